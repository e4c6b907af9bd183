import math

import numpy as np
import pytest

from lazyveh_ctrl import Vehicle
from lazyveh_ctrl.errors import VehicleParameterError
from lazyveh_ctrl.vehicle import PARAMETER_RANGES

FIELDS = ["mass", "a1", "a2", "yaw_inertia", "cornering_stiffness_front",
          "cornering_stiffness_rear"]
GOOD = dict(mass=1000.0, a1=1.0, a2=1.5, yaw_inertia=1650.0,
            cornering_stiffness_front=6e4, cornering_stiffness_rear=6e4)


def test_presets():
    names = Vehicle.presets()
    assert {"chapter", "oversteer-demo", "cadillac-srx", "bmw-5-series"} <= set(names)
    car = Vehicle.from_preset("chapter")
    assert car.params.tolist() == [1000, 1, 1.5, 1650, 60000, 60000]
    demo = Vehicle.from_preset("oversteer-demo")
    assert (demo.a1, demo.a2) == (car.a2, car.a1)
    assert demo.stability_factor < 0 < car.stability_factor
    srx = Vehicle.from_preset("cadillac-srx")
    assert "Althoff" in srx.source and srx.mass == 2278
    bmw = Vehicle.from_preset("bmw-5-series")
    assert "CarMaker" in bmw.source and bmw.yaw_inertia == 2230
    with pytest.raises(VehicleParameterError, match="unknown vehicle preset"):
        Vehicle.from_preset("batmobile")


def test_derived_and_replace():
    car = Vehicle(**GOOD)
    assert car.wheelbase == 2.5
    # The chapter prints S_kappa = 300/(v_x^2 + 750), eq. (1.66): 1/K = 750 m^2/s^2.
    CHAPTER_ONE_OVER_K = 750.0
    assert 1 / car.stability_factor == pytest.approx(CHAPTER_ONE_OVER_K, rel=1e-12)
    worse = car.replace(cornering_stiffness_rear=0.8 * 6e4)
    assert worse.cornering_stiffness_rear == 48000 and car.cornering_stiffness_rear == 6e4
    with pytest.raises(TypeError):
        car.replace(wheelbase=3.0)
    with pytest.raises(VehicleParameterError):
        car.replace(mass=-1.0)


@pytest.mark.parametrize("field", FIELDS)
@pytest.mark.parametrize("value", [0.0, -3.0, math.nan, math.inf, "1000", True, None])
def test_validation_names_field(field, value):
    kw = dict(GOOD, **{field: value})
    with pytest.raises(VehicleParameterError, match=field):
        Vehicle(**kw)


@pytest.mark.parametrize(("field", "value"), [
    ("mass", 1e-300), ("mass", 1e308), ("mass", 10**400), ("a1", 5e-324), ("a2", 5e-324),
    ("yaw_inertia", 1e300), ("cornering_stiffness_front", 1e300),
    ("cornering_stiffness_rear", 1e-300), ("a1", 1e3)])
def test_implausible_values_are_refused(field, value):
    with pytest.raises(VehicleParameterError, match=f"{field} must be between") as info:
        Vehicle(**dict(GOOD, **{field: value}))
    low, high = PARAMETER_RANGES[field]
    assert f"{low:g} and {high:g}" in str(info.value)
    Vehicle(**dict(GOOD, **{field: low}))  # the bounds themselves are allowed
    Vehicle(**dict(GOOD, **{field: high}))


@pytest.mark.parametrize(("field", "typed", "hint"), [
    ("cornering_stiffness_front", 80.0, "looks like kN/rad: did you mean 80000 N/rad?"),
    ("cornering_stiffness_rear", 1047.0, "looks like N/deg: did you mean 59988.7 N/rad?"),
    ("mass", 1.5, "looks like t: did you mean 1500 kg?"),
    ("a1", 1268.0, "looks like mm: did you mean 1.268 m?"),
    ("a2", 150.0, "looks like cm: did you mean 1.5 m?"),
    ("yaw_inertia", 1.65, "looks like t m^2: did you mean 1650 kg m^2?")])
def test_a_value_in_a_wrong_unit_is_refused_naming_the_unit(field, typed, hint):
    # The new user's car: 80 (kN/rad) per axle gave a 0.54 m/s tangent speed, silently.
    with pytest.raises(VehicleParameterError, match=f"{field} must be between") as info:
        Vehicle(**dict(GOOD, **{field: typed}))
    assert hint in str(info.value)
    assert f"got {typed:g} " in str(info.value)


def test_no_unit_hint_when_no_unit_fits():
    with pytest.raises(VehicleParameterError) as info:
        Vehicle(**dict(GOOD, mass=1e-300))
    assert "looks like" not in str(info.value)


def test_the_batch_check_is_the_vehicle_check(chapter_car):
    from lazyveh_ctrl.plant import steady_state_gains_batch

    p = np.array([chapter_car.params] * 2)
    p[1, 4] = 80.0
    with pytest.raises(VehicleParameterError, match=r"params\[1\]: cornering_stiffness_front "
                       r"must be between .*did you mean 80000 N/rad\?"):
        steady_state_gains_batch(p, 20.0)


def test_shipped_and_test_vehicles_are_inside_the_ranges(random_cars):
    # The presets (the oversteer demo among them) spread by the widest Monte Carlo
    # spread of the tests, benchmarks and report, and the seeded +-20 % cars.
    from lazyveh_ctrl.report.studies import MC_SPREAD

    widest = max([*MC_SPREAD.values(), 0.2])
    presets = [Vehicle.from_preset(n) for n in Vehicle.presets()]
    assert "oversteer-demo" in [car.name for car in presets]
    for factor in (1 - widest, 1 + widest):
        for car in presets:
            Vehicle(*(car.params * factor))
    assert len(random_cars(200)) == 200


def test_toml_round_and_errors(tmp_path):
    def write(body):
        p = tmp_path / "car.toml"
        p.write_text(body)
        return p

    lines = "\n".join(f"{k} = {v!r}" for k, v in GOOD.items())
    car = Vehicle.from_toml(write(f"[vehicle]\nname = 'x'\n{lines}\n"))
    assert car.params.tolist() == list(GOOD.values())
    cases = {
        "missing": ("[vehicle]\nmass = 1.0\n", "missing"),
        "unknown": (f"[vehicle]\n{lines}\nwheelbase = 2.5\n", "wheelbase"),
        "type": ("[vehicle]\n" + lines.replace("mass = 1000.0", "mass = '1000'") + "\n", "mass"),
        "nan": (f"[vehicle]\n{lines.replace('a1 = 1.0', 'a1 = nan')}\n", "a1"),
        "inf": (f"[vehicle]\n{lines.replace('a2 = 1.5', 'a2 = inf')}\n", "a2"),
        "negative": (f"[vehicle]\n{lines.replace('a2 = 1.5', 'a2 = -1.5')}\n", "a2"),
        "implausible": (f"[vehicle]\n{lines.replace('a2 = 1.5', 'a2 = 500.0')}\n",
                        "a2 must be between"),
        "no table": (lines, "no \\[vehicle\\] table"),
        "bad toml": ("[vehicle\n", "not valid TOML"),
    }
    for label, (body, pattern) in cases.items():
        path = write(body)
        with pytest.raises(VehicleParameterError, match=pattern) as info:
            Vehicle.from_toml(path)
        assert str(path) in str(info.value), label
    with pytest.raises(VehicleParameterError, match="cannot be read"):
        Vehicle.from_toml(tmp_path / "missing.toml")


def test_params_order_matches_core():
    from lazyveh_ctrl.core.conventions import PARAM_NAMES

    car = Vehicle(**GOOD)
    assert tuple(GOOD) == PARAM_NAMES
    np.testing.assert_array_equal(car.params, [getattr(car, f) for f in PARAM_NAMES])


# -- issue 18: one reader for every file the toolbox reads ----------------------------
def _printed_values(path):
    """The printed-values reader on ``path`` instead of the shipped file."""
    from lazyveh_ctrl.report import printed

    printed._data.cache_clear()
    saved = printed._path
    printed._path = lambda: path
    try:
        return printed._data()
    finally:
        printed._path = saved
        printed._data.cache_clear()


def _loaders():
    from lazyveh_ctrl import Maneuver
    from lazyveh_ctrl.errors import (
        LazyVehError,
        ManeuverError,
        RoadDefinitionError,
        SpeedProfileError,
    )
    from lazyveh_ctrl.roads import Road
    from lazyveh_ctrl.speed_profile import SpeedProfile

    return {"vehicle file": (Vehicle.from_toml, VehicleParameterError),
            "road file": (Road.from_toml, RoadDefinitionError),
            "speed profile file": (SpeedProfile.from_toml, SpeedProfileError),
            "maneuver file": (Maneuver.from_toml, ManeuverError),
            "printed-values file": (_printed_values, LazyVehError)}


@pytest.mark.parametrize("what", ["vehicle file", "road file", "speed profile file",
                                  "maneuver file", "printed-values file"])
def test_deeply_nested_toml_recursion_error(tmp_path, what):
    """A 10 KB ``a = [[[...]]]`` is one error naming the depth and the limit, in every loader."""
    from lazyveh_ctrl.errors import MAX_TOML_DEPTH

    load, error = _loaders()[what]
    path = tmp_path / "deep.toml"
    path.write_text("# a comment [[[\n" + "a = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(error, match=rf"^{what} '.*deep.toml' nests arrays or tables 5000 deep "
                                    rf"\(line 2\), above the limit {MAX_TOML_DEPTH}$"):
        load(path)


def test_deeply_nested_toml_is_one_line_exit_2_in_the_cli(tmp_path, capsys):
    from lazyveh_ctrl.cli import main

    path = tmp_path / "car.toml"
    path.write_text("[vehicle]\nmass = " + "[" * 5000 + "]" * 5000 + "\n")
    assert main(["steady-state", "--vehicle", str(path), "--vx", "20"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.splitlines() == [
        f"lazyveh-ctrl: error: vehicle file {str(path)!r} nests arrays or tables 5000 deep "
        "(line 2), above the limit 64"]


def test_nesting_is_counted_outside_strings_and_comments(tmp_path):
    """Brackets in strings and comments do not count; the limit itself is read."""
    from lazyveh_ctrl.errors import MAX_TOML_DEPTH, LazyVehError, read_toml

    path = tmp_path / "f.toml"
    text = ("# [[[[[[[[\n"
            'a = "[[[[\\" [[[["\n'
            "b = '[[[[[['\n"
            'c = """\n[[[[\\"""[[[""""\n'
            "d = '''[[[[\n[[[[''''\n"
            f"e = {'[' * MAX_TOML_DEPTH}1{']' * MAX_TOML_DEPTH}\n"
            "f = {g = [1, {h = 2}]}\n")
    path.write_text(text)
    data = read_toml(path, "test file", LazyVehError)
    assert data["a"] == '[[[[" [[[[' and data["b"] == "[[[[[["
    assert data["c"] == '[[[["""[[["' and data["d"] == "[[[[\n[[[['"
    assert data["f"] == {"g": [1, {"h": 2}]}
    e = data["e"]
    for _ in range(MAX_TOML_DEPTH):
        (e,) = e
    assert e == 1
    path.write_text(f"e = {'[' * (MAX_TOML_DEPTH + 1)}1{']' * (MAX_TOML_DEPTH + 1)}\n")
    with pytest.raises(LazyVehError, match=f"{MAX_TOML_DEPTH + 1} deep"):
        read_toml(path, "test file", LazyVehError)
    deep = f"e = {'[' * (MAX_TOML_DEPTH + 1)}1{']' * (MAX_TOML_DEPTH + 1)}\n"
    path.write_text("]]]]\n" + deep)  # a stray closer gives no credit to later openers
    with pytest.raises(LazyVehError, match=f"{MAX_TOML_DEPTH + 1} deep \\(line 2\\)"):
        read_toml(path, "test file", LazyVehError)


def test_every_file_is_read_through_the_one_reader():
    """No module but errors.py parses TOML: every loader calls ``errors.read_toml``."""
    import pathlib
    import re

    import lazyveh_ctrl

    root = pathlib.Path(lazyveh_ctrl.__file__).parent
    importing = re.compile(r"^\s*(?:import|from)\s+tomllib\b", re.MULTILINE)
    parsers = {path.relative_to(root).as_posix() for path in root.rglob("*.py")
               if importing.search(path.read_text(encoding="utf-8"))}
    assert parsers == {"errors.py"}
