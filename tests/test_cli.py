import json
import math
import re

import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, handling, lateral_plant
from lazyveh_ctrl.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_steady_state_json_matches_independent(capsys, tmp_path):
    body = ("[vehicle]\nmass = 1400.0\na1 = 1.4\na2 = 1.1\nyaw_inertia = 2100.0\n"
            "cornering_stiffness_front = 70000.0\ncornering_stiffness_rear = 80000.0\n")
    path = tmp_path / "over.toml"
    path.write_text(body)
    car = Vehicle.from_toml(path)
    assert car.stability_factor < 0
    code, out, err = run(capsys, "steady-state", "--vehicle", str(path), "--vx", "5", "12",
                         "--format", "json")
    assert code == 0, err
    data = json.loads(out)
    assert data["steer_behaviour"] == "oversteer"
    assert data["critical_speed"] == pytest.approx(np.sqrt(-1 / car.stability_factor))
    assert data["characteristic_speed"] is None
    for row in data["rows"]:
        plant = lateral_plant(car, row["v_x"])
        x = -np.linalg.solve(plant.A, plant.B[:, 0])
        ref = plant.C @ x + plant.D[:, 0]
        got = [row[k] for k in ("S_y", "S_r", "S_beta", "S_a", "S_kappa")]
        np.testing.assert_allclose(got, ref, rtol=1e-12)
        poles = np.sort_complex([complex(*p) for p in row["poles"]])
        np.testing.assert_allclose(poles, np.sort_complex(np.linalg.eigvals(plant.A)))


def test_steady_state_table_and_defaults(capsys):
    code, out, _ = run(capsys, "steady-state", "--preset", "chapter", "--vx", "10", "15",
                       "20", "25")
    assert code == 0
    assert "understeer" in out and "136.36" in out
    code, out, _ = run(capsys, "steady-state", "--preset", "oversteer-demo", "--format",
                       "json")
    data = json.loads(out)
    v_c = handling(Vehicle.from_preset("oversteer-demo")).critical_speed
    assert all(row["v_x"] < v_c for row in data["rows"]) and data["rows"]


@pytest.mark.parametrize("argv, pattern", [
    (["steady-state", "--vx", "0"], "--vx must be finite, between 0.001 and 1000 m/s, got 0.0"),
    (["steady-state", "--vx", "nan"], "finite"),
    (["steady-state", "--preset", "nope"], "unknown vehicle preset"),
    (["steady-state", "--vehicle", "/nonexistent.toml"], "cannot be read"),
    (["steady-state", "--vx", "abc"], "argument --vx: expected a number"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_one_line_exit_2(capsys, argv, pattern):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert pattern in err
    assert "Traceback" not in err


def test_presets_and_module_entry(capsys, fresh_python):
    code, out, _ = run(capsys, "presets")
    assert code == 0 and "cadillac-srx" in out
    proc = fresh_python.cli(["steady-state", "--vx", "-1"])  # python -m lazyveh_ctrl
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "--vx" in proc.stderr


def test_maneuver_json(capsys, tmp_path):
    png = tmp_path / "m.png"
    code, out, err = run(capsys, "maneuver", "--name", "chapter-speed-ramp", "--format", "json",
                         "--plot", str(png))
    assert code == 0, err
    data = json.loads(out)
    assert set(data["signals"]) == {"v_y", "r", "a_y", "beta", "kappa", "x_0", "y_0"}
    rec = data["signals"]["a_y"]
    assert {"max_abs_error", "t_of_max", "lag_ls", "lag_analytic"} <= set(rec)
    assert np.degrees(data["inputs"]["delta"][0]) == pytest.approx(2.06, abs=0.005)
    assert data["inputs"]["initial_state"]["v_y"] == pytest.approx(0.11, abs=0.005)
    assert png.stat().st_size > 10_000


def test_maneuver_engines_agree(capsys):
    outs = []
    for engine in ("fast", "scipy"):
        code, out, _ = run(capsys, "maneuver", "--name", "chapter-steer-ramp", "--engine",
                           engine, "--format", "json")
        assert code == 0
        outs.append(json.loads(out)["signals"]["r"]["max_abs_error"])
    assert outs[0] == pytest.approx(outs[1], abs=1e-8)


def test_icr_cli(capsys):
    from lazyveh_ctrl import steady_state_gains

    code, out, _ = run(capsys, "icr", "--x0", "0.5", "--y0", "60", "--ay-max", "6",
                       "--format", "json")
    assert code == 0
    data = json.loads(out)
    car = Vehicle.from_preset("chapter")
    s = steady_state_gains(car, data["v_x"])
    beta, kappa = data["delta"] * s[2], data["delta"] * s[4]
    assert -np.sin(beta) / kappa == pytest.approx(0.5, rel=1e-9)
    assert np.cos(beta) / kappa == pytest.approx(60.0, rel=1e-9)
    code, _, err = run(capsys, "icr", "--x0", "-5", "--y0", "60")
    assert code == 2 and "rear axle" in err and len(err.strip().splitlines()) == 1


def test_follow_json_matches_library(capsys):
    from lazyveh_ctrl import follow_road, roads

    code, out, err = run(capsys, "follow", "--road", "chapter-road-2", "--vx", "22", "--law",
                         "inverse", "--format", "json")
    assert code == 0, err
    data = json.loads(out)
    for key in ("max_cross_track_error", "rms_cross_track_error", "final_heading_error",
                "max_delta", "max_delta_rate", "max_a_y",
                "nominal_road_check", "left_road", "units", "controller_model", "plant"):
        assert key in data
    ref = follow_road(Vehicle.from_preset("chapter"), roads.chapter_road_2(), 22.0,
                      law="inverse")
    assert data["max_cross_track_error"] == pytest.approx(ref.max_cross_track_error,
                                                          rel=1e-12)
    assert data["nominal_road_check"]["feasible"] is True and data["left_road"] is False


def test_follow_with_plant_file_and_feedback(capsys, tmp_path):
    car = Vehicle.from_preset("chapter")
    worn = car.replace(cornering_stiffness_rear=0.8 * car.cornering_stiffness_rear,
                       cornering_stiffness_front=1.2 * car.cornering_stiffness_front)
    body = "[vehicle]\n" + "\n".join(
        f"{k} = {getattr(worn, k)!r}" for k in ("mass", "a1", "a2", "yaw_inertia",
                                                "cornering_stiffness_front",
                                                "cornering_stiffness_rear")) + "\n"
    path = tmp_path / "worn.toml"
    path.write_text(body)
    code, out, err = run(capsys, "follow", "--road", "chapter-road-2", "--vx", "22", "--law",
                         "inverse", "--feedback", "lqr", "--plant-vehicle", str(path),
                         "--format", "json")
    assert code == 0, err
    assert json.loads(out)["max_cross_track_error"] <= 0.1


def test_road_check_and_refusal(capsys):
    code, out, _ = run(capsys, "road", "check", "chapter-road-1", "--vx", "20", "--format",
                       "json")
    assert code == 3  # a completed check that says "not feasible"
    data = json.loads(out)
    assert data["feasible"] is False
    assert data["v_x_max"] == pytest.approx(np.sqrt(0.5 * 9.81 * 80.0), rel=1e-9)
    code, out, err = run(capsys, "follow", "--road", "chapter-road-1", "--vx", "20")
    assert code == 3 and "--no-check" in err and len(err.strip().splitlines()) == 1
    assert out == "" and "nominal road check" in err
    code, out, err = run(capsys, "follow", "--road", "chapter-road-1", "--vx", "20",
                         "--no-check")
    assert code == 0 and "nominal road check: NOT feasible (not enforced: --no-check)" in out
    code, _, err = run(capsys, "follow", "--road", "nowhere", "--vx", "20")
    assert code == 2 and "--road must be" in err
    code, _, err = run(capsys, "road", "check", "/missing.toml", "--vx", "20")
    assert code == 2 and "Traceback" not in err


HEAVY = ("control", "matplotlib", "sympy", "numba")  # and scipy.signal
LEAN_COMMANDS = [
    ("--help",),
    ("presets",),
    ("steady-state", "--preset", "chapter", "--vx", "20"),
    ("steady-state", "--preset", "oversteer-demo", "--format", "json"),
    ("icr", "--x0", "0.5", "--y0", "80"),
    ("road", "check", "chapter-road-2", "--vx", "18"),
    ("--version",),
    ("steady-state", "--preset", "oversteer-demo", "--vx", "27", "30"),  # exit 3
    ("road", "check", "chapter-road-1", "--vx", "20", "--steer-max", "2"),  # exit 3
    ("road", "check", "--help"),
    (),  # the usage, exit 2
]
LEAN_CODES = {(): 2, ("steady-state", "--preset", "oversteer-demo", "--vx", "27", "30"): 3,
              ("road", "check", "chapter-road-1", "--vx", "20", "--steer-max", "2"): 3}


def _imported(fresh_python, argv, code=0):
    """Modules a whole CLI process (`python -m lazyveh_ctrl ARGV`) has imported at its end.

    A fresh process forked from a server that preloaded numpy alone (tests/_fresh.py):
    what the server imported is among the names, so it hides no heavy import.
    """
    proc = fresh_python.cli(argv)
    assert proc.returncode == code, proc.stderr[-2000:]
    names = proc.modules
    assert "lazyveh_ctrl.cli" in names  # the command ran through the CLI
    return names


@pytest.mark.parametrize("argv", LEAN_COMMANDS, ids=lambda a: " ".join(a) or "(none)")
def test_lean_commands_import_no_heavy_package(fresh_python, argv):
    names = _imported(fresh_python, argv, LEAN_CODES.get(argv, 0))
    heavy = sorted(n for n in names if n.split(".")[0] in HEAVY
                   or n == "scipy.signal" or n.startswith("scipy.signal."))
    assert not heavy, f"lazyveh-ctrl {' '.join(argv)} imports {heavy}"
    if "road" not in argv:  # no road, no Fresnel integrals: not even scipy.special (0.2 s)
        assert "scipy" not in names, f"lazyveh-ctrl {' '.join(argv)} imports scipy"


def test_simulating_commands_do_import_control(fresh_python):
    """The check above can fail: a command that simulates shows python-control.

    The chapter's steer ramp (``maneuver``), the cheapest simulating command: 0.35
    CPU-s less than the 32 s of ``follow`` on road 2 (mostly python-control's
    import, which the check is about, either way).
    """
    names = _imported(fresh_python, ["maneuver", "--name", "chapter-steer-ramp"])
    assert "control" in names and "sympy" not in names


# -- issue 12, part 3: a CLI that explains itself ----------------------------------------
def _parsers(parser):
    """The parser and every sub-command's parser, recursively."""
    import argparse

    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                yield from _parsers(sub)


def test_no_arguments_prints_the_full_usage(capsys):
    code, out, err = run(capsys)
    assert code == 2 and out == ""
    assert err.startswith("usage: lazyveh-ctrl")
    for command in ("steady-state", "presets", "maneuver", "icr", "follow", "road",
                    "reproduce", "exit status:", "3    not feasible"):
        assert command in err, command
    code, _, err = run(capsys, "road")
    assert code == 2 and err.startswith("usage: lazyveh-ctrl road") and "check" in err


def test_version(capsys):
    import lazyveh_ctrl

    code, out, _ = run(capsys, "--version")
    assert code == 0 and out == f"lazyveh-ctrl {lazyveh_ctrl.__version__}\n"


def test_every_option_has_help_with_its_default_and_unit():
    import argparse

    from lazyveh_ctrl import cli

    seen = set()
    for parser in _parsers(cli._build_parser()):
        for action in parser._actions:
            if not action.option_strings or isinstance(
                    action, argparse._HelpAction | argparse._VersionAction):
                continue
            where = f"{parser.prog} {action.option_strings[0]}"
            seen.add(action.option_strings[0])
            assert action.help and action.help.strip(), where
            if action.default not in (None, False):
                assert "(default: " in action.help, where
                assert str(action.default) in action.help or action.type is cli._number, where
            else:
                assert "default" in action.help, where  # what happens without it
            if action.type is cli._number:
                assert re.search(r"\[(m|m/s|m/s\^2|s|deg|deg/s|-)\]", action.help), where
    assert {"--law", "--feedback", "--format", "--engine", "--ay-max", "--steer-max",
            "--steer-rate-max", "--lane-half-width", "--csv", "--series", "--file"} <= seen


def test_limit_defaults_are_the_library_defaults(capsys):
    from lazyveh_ctrl.core.model import LINEAR_TIRE_A_Y

    assert main(["road", "check", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert f"[m/s^2] (default: 0.5 g = {LINEAR_TIRE_A_Y:g}" in text
    assert "[deg] (default: 30)" in text and "[deg/s] at the road wheels (default: 30)" in text


@pytest.fixture
def reloaded_cli(monkeypatch):
    """``reload(cli)`` after the test changed a library default; the real one afterwards."""
    import importlib

    from lazyveh_ctrl import cli

    yield lambda: importlib.reload(cli)
    monkeypatch.undo()  # the library's own defaults back before the CLI reads them again
    importlib.reload(cli)


def test_the_cli_takes_its_defaults_from_the_library(capsys, monkeypatch, reloaded_cli):
    """Change a library default and the CLI's help and behaviour follow it."""
    # every module that binds the defaults is imported before the patch, so only the CLI
    # (reloaded) reads the patched values
    from lazyveh_ctrl import feasibility, follow, maps, roads, speed_profile  # noqa: F401
    from lazyveh_ctrl.core import conventions

    monkeypatch.setattr(conventions, "DELTA_MAX", math.radians(12.5))
    monkeypatch.setattr(conventions, "DELTA_RATE_MAX", math.radians(7.25))
    monkeypatch.setattr(conventions, "ICR_V_X_RANGE", (2.0, 45.0))
    monkeypatch.setitem(speed_profile.LONGITUDINAL_LIMITS, "a_x_min", -1.5)
    cli = reloaded_cli()
    assert cli.main(["follow", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "[deg] (default: 12.5)" in text and "at the road wheels (default: 7.25)" in text
    assert "< 0 [m/s^2] (default: -1.5)" in text
    assert cli.main(["icr", "--help"]) == 0
    assert "allowed speeds [m/s] (default: 2 45)" in capsys.readouterr().out
    code, out, err = run(capsys, "road", "check", "chapter-road-1", "--speed-profile", "limit",
                         "--format", "json")
    assert code == 0, err  # the profile brakes at -1.5 m/s^2
    car, road = Vehicle.from_preset("chapter"), roads.chapter_road_1()
    prof = speed_profile.limit(car, road, a_y_max=0.5 * 9.81, a_x_min=-1.5, a_x_max=2.0,
                               v_x_max=30.0)
    assert json.loads(out)["speed_profile"] == prof.name


def test_maneuver_lag_columns_are_explained(capsys):
    assert main(["maneuver", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "lag_ls: least-squares time shift" in text and "lag_an: the lag the adiabatic" in text
    code, out, _ = run(capsys, "maneuver", "--name", "chapter-steer-ramp")
    assert code == 0
    lines = out.splitlines()
    header = next(i for i, line in enumerate(lines) if "lag_ls [s]" in line)
    notes = [line.strip() for line in lines[header + 8:]]
    assert any(n.startswith("lag_ls: ") for n in notes)
    assert any(n.startswith("lag_an: ") for n in notes)


def test_road_check_table_has_units_and_rounded_values(capsys):
    from lazyveh_ctrl import roads

    code, out, _ = run(capsys, "road", "check", "chapter-road-1", "--vx", "20")
    assert code == 3
    assert "{" not in out and "'a_y_max'" not in out and "index (" not in out
    assert re.search(r"highest constant speed +19\.81 +m/s", out)
    assert re.search(r"max static steer +2\.745 +deg +30 \(--steer-max\)", out)
    assert re.search(r"max lateral acceleration +5 +m/s\^2 +4\.905 \(--ay-max, default: "
                     r"the linear tire's range\)", out)
    assert not re.search(r"\d\.\d{6,}", out)  # rounded: no raw floats
    assert out.rstrip().endswith("NOT FEASIBLE at this speed")
    # the finding is located by its arc length: on the 80 m arc (segment 2)
    at = re.search(r"exceeds --ay-max 4\.905 m/s\^2 at s = (\S+) m \(segment 2\)", out)
    assert at, out
    kappa = float(roads.chapter_road_1().curvature(float(at[1])))
    assert kappa == pytest.approx(1 / 80, rel=1e-12)


ROAD_WITH_A_JUMP = ('name = "jump"\n[[segments]]\ntype = "line"\nlength = 50.0\n'
                    '[[segments]]\ntype = "arc"\nlength = 100.0\ncurvature = 0.01\n')


def test_road_check_steer_rate_at_a_curvature_jump(capsys, tmp_path):
    path = tmp_path / "jump.toml"
    path.write_text(ROAD_WITH_A_JUMP)
    code, out, _ = run(capsys, "road", "check", str(path), "--vx", "15")
    assert code == 3
    assert re.search(r"max static steer rate +inf \(curvature jump\) +deg/s", out)
    assert "None" not in out and "inf rad/s" not in out
    code, out, _ = run(capsys, "road", "check", str(path), "--vx", "15", "--format", "json")
    data = json.loads(out)
    assert code == 3 and data["max_delta_rate"] is None
    assert data["units"]["max_delta_rate"] == "rad/s"
    assert any("unbounded" in w and "curvature jump" in w for w in data["warnings"])
    assert not any("inf" in w.split() for w in data["warnings"])


def test_limit_flags_in_degrees(capsys):
    import math

    code, out, _ = run(capsys, "road", "check", "chapter-road-2", "--vx", "22", "--format",
                       "json")
    assert code == 0 and json.loads(out)["feasible"] is True
    code, out, _ = run(capsys, "road", "check", "chapter-road-2", "--vx", "22", "--steer-max",
                       "2", "--steer-rate-max", "10", "--ay-max", "6", "--format", "json")
    data = json.loads(out)
    assert code == 3 and data["feasible"] is False
    assert data["limits"] == pytest.approx({"a_y_max": 6.0, "delta_max": math.radians(2),
                                            "delta_rate_max": math.radians(10)})
    assert any("exceeds --steer-max 2 deg" in w for w in data["warnings"])
    code, out, err = run(capsys, "follow", "--road", "chapter-road-2", "--vx", "22",
                         "--ay-max", "4")
    assert code == 3 and out == "" and len(err.splitlines()) == 1
    assert "exceeds --ay-max 4 m/s^2" in err
    code, out, _ = run(capsys, "follow", "--road", "chapter-road-2", "--vx", "22",
                       "--steer-max", "2", "--no-check", "--format", "json")
    check = json.loads(out)["nominal_road_check"]
    assert code == 0 and check["feasible"] is False and check["enforced"] is False
    assert check["limits"]["delta_max"] == pytest.approx(math.radians(2))


def test_exit_statuses_in_help_and_readme(capsys):
    from pathlib import Path

    assert main(["road", "check", "--help"]) == 0
    assert re.search(r"^  3 +not feasible", capsys.readouterr().out, re.MULTILINE)
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    section = readme.split("## Command line", 1)[1].split("\n## ", 1)[0]
    text = " ".join(section.split())
    for status, words in (("0", "ok"), ("1", "internal failure"), ("2", "bad input"),
                          ("3", "not feasible"), ("130", "interrupted")):
        assert re.search(rf"\b{status}\b[^;.]*{words}", text), status


def test_steady_state_at_and_above_the_critical_speed(capsys):
    from lazyveh_ctrl import LateralPlantFamily, steady_state_gains
    from lazyveh_ctrl.errors import NearCriticalSpeedWarning

    car = Vehicle.from_preset("oversteer-demo")
    code, out, _ = run(capsys, "steady-state", "--preset", "oversteer-demo", "--vx", "27", "30")
    assert code == 3
    rows = [line for line in out.splitlines() if re.match(r" *\d+ ", line)]
    assert [r.split()[0] for r in rows] == ["27", "30"]
    assert "no steady state" not in rows[0] and "no steady state" in rows[1]
    unstable = max(LateralPlantFamily(car, [30.0]).poles()[0].real)
    assert unstable > 0 and f"{unstable:.3f}+0.000j" in rows[1]
    code, out, _ = run(capsys, "steady-state", "--preset", "oversteer-demo", "--vx", "27", "30",
                       "40", "--format", "json")
    data = json.loads(out)
    assert code == 3 and [r["steady_state"] for r in data["rows"]] == [True, False, False]
    with pytest.warns(NearCriticalSpeedWarning):
        ref = steady_state_gains(car, 27.0)
    np.testing.assert_allclose([data["rows"][0][k] for k in ("S_y", "S_r", "S_beta", "S_a",
                                                             "S_kappa")], ref, rtol=1e-12)
    for row, v in zip(data["rows"][1:], (30.0, 40.0), strict=True):
        assert row["S_y"] is None and row["S_kappa"] is None
        np.testing.assert_allclose([complex(*p) for p in row["poles"]],
                                   LateralPlantFamily(car, [v]).poles()[0])
    assert data["warnings"] and "critical speed" in data["warnings"][0]


@pytest.fixture
def worn_car(tmp_path):
    car = Vehicle.from_preset("chapter")
    worn = car.replace(cornering_stiffness_rear=0.8 * car.cornering_stiffness_rear,
                       cornering_stiffness_front=1.2 * car.cornering_stiffness_front)
    body = '[vehicle]\nname = "worn"\n' + "\n".join(
        f"{k} = {getattr(worn, k)!r}" for k in ("mass", "a1", "a2", "yaw_inertia",
                                                "cornering_stiffness_front",
                                                "cornering_stiffness_rear")) + "\n"
    path = tmp_path / "worn.toml"
    path.write_text(body)
    return path


def test_follow_names_model_and_plant_and_says_it_left_the_road(capsys, worn_car):
    argv = ["follow", "--road", "chapter-road-2", "--vx", "22", "--law", "inverse",
            "--plant-vehicle", str(worn_car)]
    code, out, err = run(capsys, *argv)
    assert code == 0, err
    assert re.search(r"controller model +chapter \(--preset chapter\)", out)
    assert re.search(r"plant \(simulated\) +worn: from --plant-vehicle .*worn\.toml", out)
    assert "nominal road check: feasible" in out and "feasible True" not in out
    assert "LEFT THE ROAD" in out and "--lane-half-width 2 m" in out
    code, out, _ = run(capsys, *argv, "--format", "json")
    data = json.loads(out)
    assert data["max_cross_track_error"] > 2.0
    assert data["left_road"] is True and data["lane_half_width"] == 2.0
    assert data["left_road_at"]["time"] > 0
    assert data["controller_model"] == "chapter" and data["plant"] == "worn"
    assert data["nominal_road_check"] | {"warnings": []} == {
        "feasible": True, "vehicle": "chapter", "enforced": True, "warnings": [],
        "limits": data["nominal_road_check"]["limits"], "a_y_limit_source": "linear tire"}
    code, out, _ = run(capsys, *argv, "--format", "json", "--lane-half-width", "1000")
    assert code == 0 and json.loads(out)["left_road"] is False


def test_follow_json_has_units_for_every_number(capsys):
    code, out, _ = run(capsys, "follow", "--road", "chapter-road-2", "--vx", "22", "--law",
                       "inverse", "--feedback", "lqr", "--format", "json")
    data = json.loads(out)
    assert code == 0 and "units" in data
    numbers = {k for k, v in data.items() if isinstance(v, float | int | list)
               and not isinstance(v, bool) and k != "units"}
    assert numbers and numbers <= set(data["units"]), numbers - set(data["units"])


def _read_csv(path):
    lines = path.read_text().splitlines()
    names = lines[0].split(",")
    values = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    return names, values


def test_maneuver_csv_and_series(capsys, tmp_path):
    from lazyveh_ctrl import maneuvers, simulate

    path = tmp_path / "m.csv"
    code, out, err = run(capsys, "maneuver", "--name", "chapter-steer-ramp", "--csv",
                         str(path), "--format", "json", "--series")
    assert code == 0, err
    names, values = _read_csv(path)
    assert names[:4] == ["time [s]", "v_x [m/s]", "delta [rad]", "v_y [m/s]"]
    assert "a_y [m/s^2]" in names and "a_y_qss [m/s^2]" in names
    assert all(re.fullmatch(r"\w+ \[[^?\]]+\]", n) for n in names), names
    car = Vehicle.from_preset("chapter")
    ref = simulate(car, maneuvers.from_preset("chapter-steer-ramp", car))
    np.testing.assert_allclose(values[:, names.index("time [s]")], ref.time, rtol=1e-14,
                               atol=0)
    np.testing.assert_allclose(values[:, names.index("r [rad/s]")], ref.outputs["r"],
                               rtol=0, atol=0)
    series = json.loads(out)["series"]
    assert list(series) == [n.split(" [")[0] for n in names]
    assert series["v_y"] == values[:, names.index("v_y [m/s]")].tolist()
    assert series["X_0"][0] is None  # inf on the straight start: null in JSON
    assert np.isinf(values[0, names.index("X_0 [m]")])


def test_follow_csv_and_series(capsys, tmp_path):
    path = tmp_path / "f.csv"
    code, out, err = run(capsys, "follow", "--road", "chapter-road-2", "--vx", "22", "--law",
                         "inverse", "--csv", str(path), "--format", "json", "--series")
    assert code == 0, err
    data = json.loads(out)
    names, values = _read_csv(path)
    assert names[0] == "time [s]" and "cross_track_error [m]" in names
    assert all(re.fullmatch(r"\w+ \[[^?\]]+\]", n) for n in names), names
    e = values[:, names.index("cross_track_error [m]")]
    assert np.max(np.abs(e)) == pytest.approx(data["max_cross_track_error"], rel=1e-12)
    assert data["series"]["cross_track_error"] == e.tolist()
    assert data["series_units"]["cross_track_error"] == "m"


def test_series_needs_json(capsys):
    code, out, err = run(capsys, "maneuver", "--name", "chapter-steer-ramp", "--series")
    assert code == 2 and out == "" and len(err.splitlines()) == 1 and "--format json" in err


MANEUVER_TOML = ('[maneuver]\nname = "my-ramp"\ntime = [0.0, 1.0, 4.0]\n'
                 'v_x = [20.0, 20.0, 25.0]\ndelta = [0.0, 0.02, 0.02]\n')


def test_maneuver_from_a_file(capsys, tmp_path):
    from lazyveh_ctrl import compare_qss
    from lazyveh_ctrl.maneuvers import Maneuver

    path = tmp_path / "m.toml"
    path.write_text(MANEUVER_TOML)
    code, out, err = run(capsys, "maneuver", "--file", str(path), "--format", "json")
    assert code == 0, err
    data = json.loads(out)
    car = Vehicle.from_preset("chapter")
    ref = compare_qss(car, Maneuver([0.0, 1.0, 4.0], [20.0, 20.0, 25.0], [0.0, 0.02, 0.02]))
    assert data["maneuver"] == "my-ramp" and data["inputs"]["v_x"] == [20.0, 20.0, 25.0]
    assert data["signals"]["a_y"]["lag_ls"] == pytest.approx(ref["a_y"].lag_ls, rel=1e-9)
    assert data["signals"]["r"]["max_abs_error"] == pytest.approx(ref["r"].max_abs_error,
                                                                  rel=1e-12)
    path.write_text(MANEUVER_TOML + "x0 = [0.1, 0.0, 0.0, 0.0, 0.0]\n")
    code, out, _ = run(capsys, "maneuver", "--file", str(path), "--format", "json")
    assert code == 0 and json.loads(out)["inputs"]["initial_state"]["v_y"] == 0.1


def test_handling_diagram_command(capsys, tmp_path):
    code, out, err = run(capsys, "handling-diagram", "--preset", "chapter", "--tire", "fiala",
                         "--mu", "0.8", "--format", "json")
    assert code == 0, err
    data = json.loads(out)
    # Fiala with static loads: both axles saturate at mu F_z, so the limit is mu g.
    assert data["a_y_limit"] == pytest.approx(0.8 * 9.81, rel=5e-3)
    assert data["limit_behaviour"] in ("understeer", "oversteer")
    assert data["units"]["understeer_gradient"] == "rad/(m/s^2)"
    a_y, grad = np.array(data["a_y"]), np.array(data["understeer_gradient"])
    car = Vehicle.from_preset("chapter")
    assert grad[0] == pytest.approx(car.stability_factor * car.wheelbase, rel=1e-6)  # K l
    assert np.all(np.diff(a_y) > 0) and a_y[-1] < data["a_y_limit"]
    plot = tmp_path / "hd.png"
    code, out, err = run(capsys, "handling-diagram", "--tire", "fiala", "--mu", "0.8",
                         "--plot", str(plot))
    assert code == 0 and plot.stat().st_size > 1000 and "limit a_y 7.848 m/s^2" in out
    for argv, words in ((["--mu", "0.8"], "--tire/--mu: tire mu [-] is not used by the linear"),
                        (["--tire", "pacejka", "--mu", "0.8"], "Magic Formula shape factor"),
                        (["--tire", "fiala"], "mu [-] (the friction coefficient")):
        code, out, err = run(capsys, "handling-diagram", *argv)
        assert code == 2 and words in err and len(err.strip().splitlines()) == 1, err


def test_follow_along_the_limit_profile(capsys, tmp_path):
    from lazyveh_ctrl import follow_road, roads, speed_profile

    flags = ("--ay-max", "4", "--ax-min", "-3", "--ax-max", "2", "--vmax", "30")
    png, csv = tmp_path / "run.png", tmp_path / "run.csv"
    code, out, err = run(capsys, "follow", "--road", "chapter-road-1", "--speed-profile",
                         "limit", *flags, "--law", "inverse", "--feedback", "lqr",
                         "--format", "json", "--plot", str(png), "--csv", str(csv))
    assert code == 0, err
    assert png.stat().st_size > 10_000
    names, values = _read_csv(csv)
    data = json.loads(out)
    car, road = Vehicle.from_preset("chapter"), roads.chapter_road_1()
    prof = speed_profile.limit(car, road, a_y_max=4.0, a_x_min=-3.0, a_x_max=2.0, v_x_max=30.0)
    lib = follow_road(car, road, prof, law="inverse", feedback="lqr", a_y_max=4.0)
    assert data["max_cross_track_error"] == pytest.approx(lib.max_cross_track_error, rel=1e-12)
    assert data["duration"] == pytest.approx(float(prof.time(road.length)), rel=1e-12)
    assert data["v_x_samples"]["max"] == pytest.approx(float(prof.v_x.max()), rel=1e-12)
    assert data["max_longitudinal_acceleration"] == pytest.approx(3.0, rel=1e-9)
    assert data["units"]["duration"] == "s" and data["v_x"] is None
    assert data["nominal_road_check"]["feasible"] is True
    speed = values[:, names.index("v_x [m/s]")]
    np.testing.assert_allclose(speed, np.asarray(lib.v_x_samples), rtol=1e-9)
    assert speed.min() < speed.max()


def test_road_check_along_a_profile_file(capsys, tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("[profile]\ns = [0.0, 400.0, 800.0]\nv_x = [15.0, 25.0, 15.0]\n")
    code, out, err = run(capsys, "road", "check", "chapter-road-1", "--speed-profile",
                         str(path), "--ay-max", "4", "--format", "json")
    assert code == 3, err  # 25 m/s on the 80 m arc is 7.8 m/s^2
    data = json.loads(out)
    assert data["speed_profile"] == "p" and not data["feasible"]
    assert data["limiting_segment"]["index"] == 2  # the arc of radius 80 m
    assert any("segment 2" in w for w in data["warnings"])
    code, out, err = run(capsys, "road", "check", "chapter-road-1", "--speed-profile",
                         "limit", "--ay-max", "4")
    assert code == 0 and "feasible along this speed profile" in out


@pytest.mark.parametrize("argv, words", [
    (("--vx", "20", "--ax-min", "-3"), "--ax-min shape(s) --speed-profile limit"),
    (("--speed-profile", "limit", "--ax-min", "2"), "argument --ax-min: must be finite and < 0"),
    (("--speed-profile", "limit", "--vx", "20"), "not allowed with argument"),
    (("--speed-profile", "nothere.toml"), "cannot be read"),
])
def test_bad_speed_flags_are_one_line_errors(capsys, argv, words):
    code, out, err = run(capsys, "follow", "--road", "chapter-road-1", *argv)
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1, err


def test_tire_flags_on_follow_and_maneuver(capsys, tmp_path):
    import dataclasses

    from lazyveh_ctrl import Tire, follow_road, maneuvers, roads
    from lazyveh_ctrl.laziness import compare_qss
    from lazyveh_ctrl.nonlinear import simulate_nonlinear

    bend = tmp_path / "bend.toml"
    bend.write_text('name = "bend"\n[[segments]]\ntype = "clothoid"\nlength = 30.0\n'
                    'curvature_start = 0.0\ncurvature_end = 0.02\n[[segments]]\n'
                    'type = "arc"\nlength = 40.0\ncurvature = 0.02\n')
    code, out, err = run(capsys, "follow", "--road", str(bend), "--vx", "13", "--law",
                         "inverse", "--feedback", "lqr", "--tire", "fiala", "--mu", "0.9",
                         "--format", "json")
    assert code == 0, err
    data = json.loads(out)
    car = Vehicle.from_preset("chapter")
    fiala = dataclasses.replace(car, tire=Tire("fiala", mu=0.9))
    lib = follow_road(car, roads.Road.from_toml(bend), 13.0, law="inverse",
                      feedback="lqr", plant=fiala)
    assert data["plant_tire"] == "fiala"
    assert data["max_cross_track_error"] == pytest.approx(lib.max_cross_track_error, rel=1e-12)
    code, out, err = run(capsys, "maneuver", "--name", "chapter-steer-ramp", "--tire",
                         "fiala", "--mu", "0.9", "--format", "json")
    assert code == 0, err
    data = json.loads(out)
    m = maneuvers.chapter_steer_ramp(car)
    ref = compare_qss(car, m, simulate_nonlinear(fiala, m))
    assert data["engine"] == "dop853" and data["tire"] == "fiala"
    assert data["signals"]["r"]["max_abs_error"] == pytest.approx(ref["r"].max_abs_error,
                                                                  rel=1e-9)
    code, _, err = run(capsys, "maneuver", "--name", "chapter-steer-ramp", "--tire", "fiala",
                       "--mu", "0.9", "--engine", "fast")
    assert code == 2 and "--engine 'fast' is the linear tire's kernel" in err


# -- issue 17: one unit convention, --csv everywhere, the grid as asked for -------------
def _csv_rows(text):
    lines = text.splitlines()
    return lines[0].split(","), [line.split(",") for line in lines[1:]]


def test_csv_dash_is_stdout_instead_of_the_table(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "maneuver", "--name", "chapter-steer-ramp", "--csv", "-")
    assert code == 0, err
    assert not (tmp_path / "-").exists() and list(tmp_path.iterdir()) == []
    names, rows = _csv_rows(out)
    assert names[:3] == ["time [s]", "v_x [m/s]", "delta [rad]"]
    assert all(len(row) == len(names) for row in rows) and len(rows) > 100
    assert "lag_ls" not in out  # the CSV takes the table's place
    file = tmp_path / "m.csv"
    assert main(["maneuver", "--name", "chapter-steer-ramp", "--csv", str(file)]) == 0
    capsys.readouterr()
    assert file.read_text() == out
    code, out, err = run(capsys, "maneuver", "--name", "chapter-steer-ramp", "--csv", "-",
                         "--format", "json")
    assert code == 2 and out == "" and len(err.splitlines()) == 1 and "--csv" in err


def test_steady_state_csv(capsys, tmp_path):
    from lazyveh_ctrl import LateralPlantFamily, steady_state_gains

    car = Vehicle.from_preset("oversteer-demo")
    code, out, err = run(capsys, "steady-state", "--preset", "oversteer-demo", "--vx", "10",
                         "20", "30", "--csv", "-")
    assert code == 3, err  # 30 m/s is above the critical speed
    names, rows = _csv_rows(out)
    assert names[:6] == ["v_x [m/s]", "S_y [m/s/rad]", "S_r [1/s]", "S_beta [1]",
                         "S_a [m/s^2/rad]", "S_kappa [1/(m rad)]"]
    values = np.array(rows, dtype=float)
    np.testing.assert_array_equal(values[:, 0], [10.0, 20.0, 30.0])
    np.testing.assert_allclose(values[:2, 1:6], [steady_state_gains(car, v) for v in (10, 20)],
                               rtol=1e-15)
    assert np.isnan(values[2, 1:6]).all()
    poles = LateralPlantFamily(car, [10.0, 20.0, 30.0]).poles()
    got = values[:, 6::2] + 1j * values[:, 7::2]
    np.testing.assert_allclose(got, poles, rtol=1e-15)
    path = tmp_path / "ss.csv"
    code, out, _ = run(capsys, "steady-state", "--vx", "20", "--csv", str(path))
    assert code == 0 and "S_a [m/s^2/rad]" in out and path.read_text().startswith("v_x [m/s],")


def test_road_check_csv(capsys, tmp_path):
    from lazyveh_ctrl import roads, steady_state_gains

    path = tmp_path / "rc.csv"
    code, out, err = run(capsys, "road", "check", "chapter-road-2", "--vx", "20", "--csv",
                         str(path))
    assert code == 0, err and "feasible at this speed" in out
    names, values = _read_csv(path)
    assert names == ["s [m]", "kappa [1/m]", "v_x [m/s]", "a_y [m/s^2]", "delta [rad]",
                     "delta_rate [rad/s]"]
    s, kappa = values[:, 0], values[:, 1]
    np.testing.assert_allclose(kappa, roads.chapter_road_2().curvature(s), rtol=1e-12)
    s_kappa = steady_state_gains(Vehicle.from_preset("chapter"), 20.0)[4]
    np.testing.assert_allclose(values[:, 4], kappa / s_kappa, rtol=1e-12)
    np.testing.assert_allclose(values[:, 3], 20.0**2 * kappa, rtol=1e-12)
    code, out, _ = run(capsys, "road", "check", "chapter-road-2", "--vx", "20", "--csv", "-")
    assert code == 0 and out == path.read_text()


def test_csv_time_columns_read_as_the_grid_asked_for(capsys, tmp_path):
    code, out, err = run(capsys, "maneuver", "--name", "chapter-steer-ramp", "--csv", "-")
    assert code == 0, err
    times = [row[0] for row in _csv_rows(out)[1]]
    assert times[:40] == [repr(k / 100) for k in range(40)]  # 0.35, not 0.35000000000000003
    # a road that lasts a whole number of steps at 22 m/s, its join on a step
    road = tmp_path / "r.toml"
    road.write_text('name = "r"\n[[segments]]\ntype = "line"\nlength = 110.0\n'
                    '[[segments]]\ntype = "clothoid"\nlength = 110.0\n'
                    'curvature_start = 0.0\ncurvature_end = 0.002\n')
    code, out, err = run(capsys, "follow", "--road", str(road), "--vx", "22", "--csv", "-")
    assert code == 0, err
    times = [row[0] for row in _csv_rows(out)[1]]
    assert times == [repr(k / 100) for k in range(1001)]


def test_every_table_states_its_units(capsys):
    code, out, _ = run(capsys, "steady-state", "--vx", "20")
    header = next(line for line in out.splitlines() if line.lstrip().startswith("v_x"))
    for name in ("S_y [m/s/rad]", "S_r [1/s]", "S_beta [-]", "S_a [m/s^2/rad]",
                 "S_kappa [1/(m rad)]", "poles [1/s]"):
        assert name in header
    argv = ["follow", "--road", "chapter-road-2", "--vx", "22", "--law", "inverse"]
    code, out, _ = run(capsys, *argv)
    assert code == 0
    steer = re.search(r"max steer +(\S+) deg\n", out)
    rate = re.search(r"max steer rate +(\S+) deg/s\n", out)
    code, data, _ = run(capsys, *argv, "--format", "json")
    data = json.loads(data)
    assert data["units"]["max_delta"] == "rad"
    assert float(steer[1]) == pytest.approx(np.degrees(data["max_delta"]), rel=1e-5)
    assert float(rate[1]) == pytest.approx(np.degrees(data["max_delta_rate"]), rel=1e-5)
    assert " rad\n" not in out.split("max steer", 1)[1]


def test_the_unit_convention_is_in_every_help(capsys):
    from lazyveh_ctrl import cli

    for parser in _parsers(cli._build_parser()):
        text = parser.format_help()
        assert "units:\n  tables print steer angles in deg" in text, parser.prog


def test_presets_json_has_units(capsys):
    code, out, _ = run(capsys, "presets", "--format", "json")
    data = json.loads(out)
    assert code == 0 and data["units"]["mass"] == "kg"
    assert set(data["units"]) <= set(data["vehicles"]["chapter"])


def _printed_labels(out: str, header: str) -> list[str]:
    """The row labels of a printed table, a wrapped one joined again."""
    lines = out.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header)) + 1
    labels = []
    for line in lines[start:]:
        if line.startswith("  "):
            labels[-1] += " " + line.strip()
        else:
            labels.append(line[:58].strip())
    return labels


def test_reproduce_prints_every_name_in_full_and_once(capsys, monkeypatch):
    import types

    from lazyveh_ctrl import report
    from lazyveh_ctrl.report import TableRow, chapter_printed

    rows = [TableRow(p.key, p.quantity, p.printed, 1.0, p.unit, p.kind)
            for p in chapter_printed().values()]
    fake = types.SimpleNamespace(figures=[], out="x", wall_time=1.0, basis="chapter",
                                 rows=rows)
    monkeypatch.setattr(report, "reproduce", lambda *a, **k: fake)
    assert main(["reproduce"]) == 0
    labels = _printed_labels(capsys.readouterr().out, "quantity")
    assert len(labels) == len(rows) == len(set(labels))
    assert labels == [" ".join(r.quantity.split()) for r in rows]
    assert any(len(label) > 100 for label in labels)  # long ones are wrapped, not cut
    from lazyveh_ctrl.report.table import CAR_ROWS, StudyRow

    rows = [StudyRow(r.key, r.quantity.format(v=f"{10 + k:.3g}"), 1.0, r.unit, compared=True,
                     chapter_car=2.0) for k, r in enumerate(CAR_ROWS)]
    fake = types.SimpleNamespace(figures=[], out="x", wall_time=1.0, basis="car",
                                 speeds=types.SimpleNamespace(notes=[]), car_rows=rows)
    assert main(["reproduce", "--compare-chapter"]) == 0
    out = capsys.readouterr().out
    labels = _printed_labels(out, "quantity")
    assert labels == [r.quantity for r in rows] and len(set(labels)) == len(rows)
    assert re.search(r"^quantity +this car +chapter car$", out, re.MULTILINE)


@pytest.mark.parametrize("kwargs, words", [
    (dict(time=[0.0, 1.0], v_x=[10.0, -1.0], delta=[0.0, 0.0]), "got -1.0 at t = 1.0 s"),
    (dict(time=[0.0, 2.0, 1.0], v_x=[10.0] * 3, delta=[0.0] * 3), "got 2.0 then 1.0"),
    (dict(time=[0.0, math.nan], v_x=[10.0] * 2, delta=[0.0] * 2), "finite s, got nan"),
    (dict(time=[0.0, 1.0], v_x=[10.0] * 2, delta=[0.0] * 2, x0=[0.0]),
     "x0 (the initial state) must be 5 finite values"),
])
def test_library_messages_are_right_at_their_source(capsys, tmp_path, kwargs, words):
    """No numpy reprs in a maneuver's messages, in the library and through the CLI."""
    from lazyveh_ctrl.errors import ManeuverError
    from lazyveh_ctrl.maneuvers import Maneuver

    with pytest.raises(ManeuverError) as info:
        Maneuver(**kwargs)
    assert words in str(info.value) and "np." not in str(info.value)
    if math.isnan(kwargs["time"][-1]) or "x0" in kwargs:
        return  # the file below writes no nan; the CLI reads x0's length itself
    body = "[maneuver]\n" + "".join(f"{k} = {v!r}\n" for k, v in kwargs.items())
    (tmp_path / "m.toml").write_text(body)
    code, out, err = run(capsys, "maneuver", "--file", str(tmp_path / "m.toml"))
    assert code == 2 and words in err and "np." not in err


def test_a_library_error_names_its_argument_and_the_cli_its_flag(capsys):
    import pickle

    from lazyveh_ctrl.errors import LazyVehError, OperatingPointError, check_positive

    with pytest.raises(OperatingPointError) as info:
        check_positive("a_y_max", -1.0, "m/s^2")
    exc = info.value
    assert exc.argument == "a_y_max"
    flagged = exc.named({"a_y_max": "--ay-max"})
    assert type(flagged) is OperatingPointError and flagged.argument == "--ay-max"
    assert str(flagged) == "--ay-max must be finite and > 0 m/s^2, got -1.0"
    assert exc.named({"v_x": "--vx"}) is exc
    assert pickle.loads(pickle.dumps(exc)).argument == "a_y_max"  # from a worker process
    with pytest.raises(TypeError, match="must start with it"):
        LazyVehError("the speed is wrong", argument="v_x")
    for argv, words in ((["icr", "--x0", "1", "--y0", "50", "--vx-range", "5", "2"],
                         "error: --vx-range must be (low, high) m/s"),
                        (["road", "check", "chapter-road-1", "--speed-profile", "limit",
                          "--preset", "oversteer-demo"], "error: --vmax must be below the "
                                                         "critical speed 27.3861 m/s"),
                        (["road", "check", "chapter-road-1", "--speed-profile", "limit",
                          "--ax-max=-1"], "argument --ax-max: must be finite and > 0 m/s^2")):
        code, out, err = run(capsys, *argv)
        assert code == 2 and words in err and len(err.splitlines()) == 1, err
    # the flag's range refuses --ax-max=-1 as it is read; the library's own error names it too
    from lazyveh_ctrl import roads, speed_profile
    from lazyveh_ctrl.cli import FLAGS

    with pytest.raises(LazyVehError) as info:
        speed_profile.limit(Vehicle.from_preset("chapter"), roads.chapter_road_1(),
                            **dict(speed_profile.LONGITUDINAL_LIMITS, a_y_max=4.0, a_x_max=-1))
    assert str(info.value.named(FLAGS)).startswith("--ax-max must be finite and > 0 m/s^2")
    code, out, _ = run(capsys, "steady-state", "--preset", "oversteer-demo", "--vx", "30",
                       "--format", "json")
    assert json.loads(out)["warnings"][0].startswith("--vx must be below the critical speed")


def test_follow_prints_the_braking_with_its_sign(capsys):
    from lazyveh_ctrl import roads, speed_profile

    flags = ("follow", "--road", "chapter-road-2", "--speed-profile", "limit", "--ay-max",
             "3", "--vmax", "25")
    code, out, err = run(capsys, *flags)
    assert code == 0, err
    prof = speed_profile.limit(Vehicle.from_preset("chapter"), roads.chapter_road_2(),
                               a_y_max=3.0, v_x_max=25.0,
                               **{k: v for k, v in speed_profile.LONGITUDINAL_LIMITS.items()
                                  if k != "v_x_max"})
    braking = re.search(r"max braking \(a_x < 0\) +(\S+) m/s\^2", out)
    driving = re.search(r"max longitudinal acceleration +(\S+) m/s\^2", out)
    assert float(braking[1]) == pytest.approx(-3.0) and float(driving[1]) == pytest.approx(2.0)
    code, out, _ = run(capsys, *flags, "--format", "json")
    a_x = json.loads(out)["longitudinal_acceleration"]
    a = prof.acceleration(prof.s)
    assert a_x["min"] == pytest.approx(a.min()) and a_x["max"] == pytest.approx(a.max())
    assert a.min() < 0 < a.max()


def test_the_road_check_takes_the_a_y_limit_of_the_plants_tire(capsys, tmp_path):
    from lazyveh_ctrl.roads import Arc, Clothoid, Line, Road

    # an arc of 50 m radius: 18 m/s needs 6.48 m/s^2, beyond 0.5 g, within mu g = 8.829
    road = Road([Line(20.0), Clothoid(40.0, 0.0, 0.02), Arc(40.0, 0.02),
                 Clothoid(40.0, 0.02, 0.0), Line(20.0)], name="tight")
    path = road.write_toml(tmp_path / "tight.toml")
    follow = ["follow", "--road", str(path), "--vx", "18"]
    code, out, err = run(capsys, *follow)
    assert code == 3 and "exceeds --ay-max 4.905 m/s^2" in err
    code, out, err = run(capsys, *follow, "--tire", "fiala", "--mu", "0.9", "--format", "json")
    assert code == 0, err
    check = json.loads(out)["nominal_road_check"]
    assert check["feasible"] is True and check["a_y_limit_source"] == "fiala tire"
    assert check["limits"]["a_y_max"] == pytest.approx(0.9 * 9.81, rel=1e-12)
    code, out, err = run(capsys, *follow, "--tire", "fiala", "--mu", "0.9", "--ay-max", "4.905")
    assert code == 3 and "exceeds --ay-max 4.905 m/s^2" in err  # a given --ay-max wins
    car = tmp_path / "fiala.toml"
    car.write_text("[vehicle]\nmass = 1000.0\na1 = 1.0\na2 = 1.5\nyaw_inertia = 1650.0\n"
                   "cornering_stiffness_front = 60000.0\ncornering_stiffness_rear = 60000.0\n"
                   "[tire]\nmodel = \"fiala\"\nmu = 0.9\n")
    code, out, err = run(capsys, "road", "check", str(path), "--vx", "18", "--vehicle", str(car))
    assert code == 0, err
    assert re.search(r"max lateral acceleration +6\.48 +m/s\^2 +8\.829 \(the fiala tire's limit",
                     out)


def test_steady_state_rows_say_whether_the_plant_is_stable(capsys):
    assert main(["steady-state", "--preset", "oversteer-demo", "--vx", "20", "30",
                 "--format", "json"]) == 3
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [r["stable"] for r in rows] == [True, False]
    assert main(["steady-state", "--preset", "oversteer-demo", "--vx", "30"]) == 3
    assert "at or above the critical speed (unstable)" in capsys.readouterr().out
