import math
import warnings

import numpy as np
import pytest

from lazyveh_ctrl import Maneuver, Vehicle, laziness_map, maneuvers, steady_state_gains
from lazyveh_ctrl.errors import LazyVehError, LinearTireWarning, ManeuverError

# Printed in the chapter, eqs. (1.71)-(1.75), to the printed digits.
CHAPTER_DELTA_M1_DEG = 2.06
CHAPTER_VY0_M1 = 0.11
CHAPTER_R0_M1 = 0.13
CHAPTER_DELTA1_M2_DEG = 2.70
CHAPTER_T1_M2 = 2.7


def test_maneuver_1_setup(chapter_car):
    m = maneuvers.chapter_speed_ramp(chapter_car)
    assert math.degrees(m.delta[0]) == pytest.approx(CHAPTER_DELTA_M1_DEG, abs=0.005)
    x0 = m.initial_state(chapter_car)
    assert x0[0] == pytest.approx(CHAPTER_VY0_M1, abs=0.005)
    assert x0[1] == pytest.approx(CHAPTER_R0_M1, abs=0.005)
    np.testing.assert_allclose(m.time, [0, 2, 4, 6, 8])
    np.testing.assert_allclose(m.v_x, [10, 25, 25, 10, 10])
    s_a = steady_state_gains(chapter_car, 25.0, output="a_y")
    assert m.delta[0] * s_a == pytest.approx(maneuvers.CHAPTER_A_Y_MAX, rel=1e-14)


def test_maneuver_2_setup(chapter_car):
    m = maneuvers.chapter_steer_ramp(chapter_car)
    assert math.degrees(m.delta[-1]) == pytest.approx(CHAPTER_DELTA1_M2_DEG, abs=0.005)
    assert m.time[1] == pytest.approx(CHAPTER_T1_M2, abs=0.05)
    assert m.duration == pytest.approx(m.time[1] + 5.0)
    np.testing.assert_array_equal(m.initial_state(chapter_car), np.zeros(5))
    slope = (m.delta[1] - m.delta[0]) / m.time[1]
    assert slope == pytest.approx(math.radians(1.0), rel=1e-14)


def test_merge_and_scenarios(chapter_car):
    m = maneuvers.chapter_merge(chapter_car)
    assert m.inputs([0.0, 1.5, 3.0])[0].tolist() == [10.0, 20.0, 30.0]
    assert math.degrees(m.inputs([1.5])[1][0]) == pytest.approx(1.5)
    # The chapter's own Fig. 1.19 and 1.21 scenarios go beyond 0.5 g.
    with pytest.warns(LinearTireWarning) as record:
        pairs = maneuvers.scenario_pairs(chapter_car)
    assert {str(w.message).split(":")[0] for w in record} == {
        "maneuver 10->30 m/s in 2.67 s", "maneuver 1->3 deg in 2 s"}
    assert set(pairs) == {"fig_1_16_speed", "fig_1_16_steer", "fig_1_19", "fig_1_20",
                          "fig_1_21", "fig_1_22"}
    a, b = pairs["fig_1_19"]
    rate = [(x.v_x[1] - x.v_x[0]) / x.time[1] for x in (a, b)]
    assert rate[0] == pytest.approx(rate[1]) == pytest.approx(maneuvers.A_X_MAX)
    a, b = pairs["fig_1_22"]
    assert b.time[1] == pytest.approx(0.5) and a.time[1] == pytest.approx(1.0)
    assert maneuvers.from_preset("chapter-merge", chapter_car).name == "chapter-merge"
    with pytest.raises(ManeuverError, match="unknown maneuver"):
        maneuvers.from_preset("nope", chapter_car)


def test_from_breakpoints_and_grid():
    m = Maneuver.from_breakpoints(v_x=[(0, 10.0), (2, 20.0)],
                                  delta=[(0, 0.0), (1.234, 0.02)], duration=4.0)
    assert m.duration == 4.0
    np.testing.assert_allclose(m.time, [0, 1.234, 2, 4])
    grid = m.timepts(0.1)
    assert set(m.time) <= set(grid)
    assert np.all(np.diff(grid) > 0)
    v, d = m.inputs([3.0])
    assert (v[0], d[0]) == (20.0, 0.02)


@pytest.mark.parametrize("kwargs, pattern", [
    (dict(time=[0, 1, 1], v_x=[10, 10, 10], delta=[0, 0, 0]), "strictly increasing"),
    (dict(time=[0, 2, 1], v_x=[10, 10, 10], delta=[0, 0, 0]), "strictly increasing"),
    (dict(time=[0, 1], v_x=[10, 0], delta=[0, 0]), "v_x must be finite, between 0.001 and"),
    (dict(time=[0, 1], v_x=[10, -3], delta=[0, 0]), "v_x must be finite, between 0.001 and"),
    (dict(time=[0, 1], v_x=[10, np.nan], delta=[0, 0]), "finite"),
    (dict(time=[0, np.inf], v_x=[10, 10], delta=[0, 0]), "finite"),
    (dict(time=[0, 1], v_x=[10, 10], delta=[0, np.inf]), "finite"),
    (dict(time=[0, 1, 2], v_x=[10, 10], delta=[0, 0, 0]), "same length"),
    (dict(time=[0], v_x=[10], delta=[0]), "at least 2"),
    (dict(time=[0, 1], v_x=[10, 10], delta=[0, 0], x0=[0, 0]),
     r"x0 \(the initial state\) must be 5"),
])
def test_bad_maneuvers(kwargs, pattern):
    with pytest.raises(ManeuverError, match=pattern):
        Maneuver(**kwargs)


def test_linear_tire_warning(chapter_car):
    with pytest.warns(LinearTireWarning, match="linear-tire"):
        maneuvers.steer_ramp(chapter_car, 25.0, 0.0, math.radians(4.0), 2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        maneuvers.chapter_speed_ramp(chapter_car)
        maneuvers.chapter_steer_ramp(chapter_car)


@pytest.mark.parametrize("name", ["chapter", "cadillac-srx", "bmw-5-series", "oversteer-demo"])
def test_presets_for_other_cars_reach_the_steady_state_a_y(name):
    """Maneuver 1 for any car: after the 2 s hold at 25 m/s, a simulation (scipy)
    reaches the a_y the recipe asks of the steady state, 4.91 m/s^2, unless the car
    is near its critical speed and so is not lazy."""
    from lazyveh_ctrl import handling, simulate

    car = Vehicle.from_preset(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LinearTireWarning)
        m = maneuvers.chapter_speed_ramp(car)
    end_of_hold = m.time[2]
    resp = simulate(car, m, engine="scipy", timepts=m.timepts(0.01))
    a_y = resp.outputs["a_y"][np.argmin(np.abs(resp.time - end_of_hold))]
    v_c = handling(car).critical_speed
    if v_c == np.inf:  # no critical speed
        assert a_y == pytest.approx(maneuvers.CHAPTER_A_Y_MAX, rel=2e-5)
    else:  # v_c = 27.4 m/s: at 25 m/s the slow pole has not settled in 2 s
        assert v_c < 1.1 * 25.0 and a_y < 0.8 * maneuvers.CHAPTER_A_Y_MAX


def test_too_fine_a_time_grid_is_refused_before_allocating(chapter_car):
    m = maneuvers.chapter_speed_ramp(chapter_car)
    with pytest.raises(ManeuverError, match=r"dt = 1e-09 s over 8 s would have 8e\+09 samples, "
                                            r"above the limit of 1e\+07; use a larger dt"):
        m.timepts(1e-9)
    assert m.timepts(1e-5).size > 8e5  # a fine grid below the limit is fine


def test_acceleration_is_the_slope_of_the_speed_history(chapter_car):
    # maneuver 1: 10 -> 25 m/s in 2 s (7.5 m/s^2), held, back down, held (Sect. 1.3.1)
    m = maneuvers.chapter_speed_ramp(chapter_car)
    t = np.array([-1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
    np.testing.assert_array_equal(
        m.acceleration(t), [0.0, 7.5, 7.5, 0.0, 0.0, -7.5, -7.5, 0.0, 0.0, 0.0, 0.0])
    # between breakpoints it is the difference quotient of inputs() exactly where v_x is
    # linear; at a breakpoint the later segment's, at the end the last one's
    odd = Maneuver([0.0, 0.3, 1.1, 2.0], [12.0, 12.9, 11.3, 11.3], [0.0] * 4)
    np.testing.assert_allclose(odd.acceleration([0.0, 0.1, 0.3, 0.7, 1.1, 2.0]),
                               [3.0, 3.0, -2.0, -2.0, 0.0, 0.0], rtol=1e-13)
    h = 1e-4
    for s in (0.15, 0.6, 1.5):
        v0, v1 = odd.inputs([s - h, s + h])[0]
        assert odd.acceleration(s) == pytest.approx((v1 - v0) / (2 * h), rel=1e-9)
    ramp_end = Maneuver([0.0, 1.0], [10.0, 14.0], [0.0, 0.0])
    assert ramp_end.acceleration(1.0) == 4.0 and ramp_end.acceleration(1.0 + 1e-9) == 0.0


def test_a_maneuver_file_reads_as_the_constructor(tmp_path):
    path = tmp_path / "ramp.toml"
    path.write_text('[maneuver]\ntime = [0.0, 1.0, 4.0]\nv_x = [20.0, 20.0, 25.0]\n'
                    'delta = [0.0, 0.02, 0.02]\nx0 = [0.1, 0.0, 0.0, 0.0, 0.0]\n')
    m = Maneuver.from_toml(path)
    ref = Maneuver([0.0, 1.0, 4.0], [20.0, 20.0, 25.0], [0.0, 0.02, 0.02],
                   x0=[0.1, 0.0, 0.0, 0.0, 0.0])
    assert m.name == "ramp" and m.description == "breakpoints from ramp.toml"
    for key in ("time", "v_x", "delta", "x0"):
        np.testing.assert_array_equal(getattr(m, key), getattr(ref, key))
    path.write_text(path.read_text().replace("delta", "steer"))
    with pytest.raises(ManeuverError, match=r"ramp\.toml.*unknown keys \['steer'\]"):
        Maneuver.from_toml(path)


# -- issue 18 --------------------------------------------------------------------------
def test_maneuver_accepts_a_speed_of_1e_320_m_s():
    """The one speed range (plant.check_speed): its message, with the time, and its ends."""
    from lazyveh_ctrl.errors import OperatingPointError
    from lazyveh_ctrl.plant import SPEED_RANGE, check_speed

    for bad in (1e-320, 0.5 * SPEED_RANGE[0], 2 * SPEED_RANGE[1]):
        with pytest.raises(OperatingPointError) as ref:
            check_speed(np.array([20.0, bad]))
        with pytest.raises(ManeuverError) as got:
            Maneuver([0.0, 1.0, 2.0], [20.0, bad, 20.0], [0.0, 0.0, 0.0])
        assert str(got.value) == f"{ref.value} at t = 1.0 s" and got.value.argument == "v_x"
    ends = Maneuver([0.0, 1.0], list(SPEED_RANGE), [0.0, 0.0])
    assert ends.v_x.tolist() == list(SPEED_RANGE)


def _maneuver_file(tmp_path, time, v_x=(20.0, 20.0), delta=(0.0, 0.01)):
    path = tmp_path / "m.toml"
    path.write_text(f"[maneuver]\ntime = {list(time)!r}\nv_x = {list(v_x)!r}\n"
                    f"delta = {list(delta)!r}\n")
    return str(path)


@pytest.mark.parametrize("duration", [5e-3, 1e-9])
def test_maneuver_files_a_5_ms_and_a_1e_9_s_maneuver(tmp_path, capsys, chapter_car, duration):
    """Sampled at MIN_STEPS steps; the three engines agree; the CLI runs each (exit 0)."""
    from lazyveh_ctrl import simulate
    from lazyveh_ctrl.cli import main

    m = Maneuver([0.0, duration], [20.0, 20.0], [0.0, 0.01])
    grid = maneuvers.time_grid([m])
    np.testing.assert_allclose(grid, np.linspace(0.0, duration, maneuvers.MIN_STEPS + 1),
                               rtol=1e-12, atol=1e-9 * duration)
    ends = {e: simulate(chapter_car, m, engine=e).states[:, -1]
            for e in ("fast", "control", "scipy")}
    assert np.all(ends["fast"] != 0)
    for e in ("control", "scipy"):
        np.testing.assert_allclose(ends[e], ends["fast"], rtol=1e-5, atol=1e-12)
    path = _maneuver_file(tmp_path, [0.0, duration])
    for engine in ("fast", "control", "scipy"):
        code = main(["maneuver", "--file", path, "--engine", engine, "--format", "json"])
        out, err = capsys.readouterr()
        assert (code, err) == (0, ""), err
        assert "timepts" not in out


@pytest.mark.parametrize("engine", ["fast", "control", "scipy"])
def test_maneuver_files_times_near_1e14_s_with_a_speed_ramp(tmp_path, capsys, chapter_car,
                                                             engine):
    """Refused in one line (doubles there are 0.0156 s apart), before any engine runs;
    a grid given to simulate likewise."""
    from lazyveh_ctrl import simulate
    from lazyveh_ctrl.cli import main

    path = _maneuver_file(tmp_path, [1e14, 1e14 + 1, 1e14 + 3], [10.0, 20.0, 20.0],
                          [0.01] * 3)
    assert main(["maneuver", "--file", path, "--engine", engine]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.splitlines() == [
        f"lazyveh-ctrl: error: --file: maneuver file {path!r}: [maneuver] time must be within "
        f"-1e+06 to 1e+06 s (doubles there are {np.spacing(maneuvers.MAX_TIME):.2g} s apart), "
        "got 100000000000000.0 s; shift the times to start near 0"]
    m = Maneuver([0.0, 1.0, 3.0], [10.0, 20.0, 20.0], [0.01] * 3)
    with pytest.raises(ManeuverError, match=r"^timepts must be within -1e\+06 to 1e\+06 s"):
        simulate(chapter_car, m, timepts=[1e14, 1e14 + 16.0], engine=engine)


def test_maneuver_times_far_from_0_but_resolvable_give_the_same_run(chapter_car):
    """A speed ramp starting at 9e5 s is the one starting at 0, shifted; a grid whose steps
    doubles cannot hold there is refused, naming the step and the shift."""
    from lazyveh_ctrl import simulate

    at_0 = Maneuver([0.0, 1.0, 3.0], [10.0, 20.0, 20.0], [0.01] * 3)
    late = Maneuver(at_0.time + 9e5, at_0.v_x, at_0.delta)
    a, b = simulate(chapter_car, at_0), simulate(chapter_car, late)
    np.testing.assert_allclose(b.time - 9e5, a.time, atol=1e-9)
    np.testing.assert_allclose(b.states, a.states, rtol=1e-6, atol=1e-9)
    tiny = Maneuver([9e5, 9e5 + 1e-9], [20.0, 20.0], [0.0, 0.01])
    with pytest.raises(ManeuverError, match=r"^time from 900000.0 to 900000.000000001 s "
                                            r"cannot be sampled at steps of 1.04774e-10 s"
                                            r".*start near 0$"):
        tiny.timepts()
    with pytest.raises(ManeuverError, match=r"^timepts steps must be at least 9.31e-10 s \(8 "
                                            r"spacings of doubles near 900000 s\)"):
        simulate(chapter_car, late, timepts=9e5 + 1e-10 * np.arange(3))


@pytest.mark.parametrize(("make", "argument"), [
    (lambda: Maneuver.from_breakpoints(v_x=[], delta=[(0, 0.0)]), "v_x"),
    (lambda: Maneuver.from_breakpoints(v_x=[(0, 20.0, 1.0)], delta=[(0, 0.0)]), "v_x"),
    (lambda: Maneuver.from_breakpoints(v_x=[0, 20.0, 1.0, 20.0], delta=[(0, 0.0)]), "v_x"),
    (lambda: Maneuver.from_breakpoints(v_x=[(0, 20.0)], delta=[[(0, 0.0)]]), "delta"),
    (lambda: Maneuver.from_breakpoints(v_x=[(0, 20.0)], delta=[(0, "a")]), "delta"),
    (lambda: Maneuver.from_breakpoints(v_x=[(0, 20.0)], delta=[(0, 0.0)], duration="ab"),
     "duration"),
    (lambda: Maneuver([0, 1], [20, 20], [0, 0], x0="abcde"), "x0"),
    (lambda: Maneuver([0, 1], [20, 20], [0, 0], x0=[0, 0, 0, 0, True]), "x0"),
    (lambda: Maneuver([0, 1], [20, 20], [0, 0], name=5), "name"),
    (lambda: Maneuver([0, 1], [20, 20], [0, 0], description=None), "description"),
    (lambda: maneuvers.time_grid([]), "maneuvers"),
    (lambda: maneuvers.time_grid([None]), "maneuvers"),
])
def test_api_errors_that_escape_the_hierarchy_maneuver(make, argument):
    """Each bad argument is a ManeuverError (a LazyVehError) whose message starts with it."""
    with pytest.raises(ManeuverError) as info:
        make()
    assert info.value.argument == argument and str(info.value).startswith(argument)


def _zeros(obj):
    """Every float zero in a JSON document, as its sign (+1.0 or -1.0)."""
    if isinstance(obj, float):
        return [math.copysign(1.0, obj)] if obj == 0 else []
    items = obj.values() if isinstance(obj, dict) else obj if isinstance(obj, list) else []
    return [z for v in items for z in _zeros(v)]


@pytest.mark.parametrize("argv", [
    ["maneuver", "--name", "chapter-steer-ramp", "--format", "json"],
    ["icr", "--x0", "-0", "--y0", "50", "--format", "json"],
])
def test_negative_zero_still_appears_in_json(capsys, argv):
    """maneuver's inputs.initial_state.v_y and icr's x_0 and beta: 0.0, never -0.0."""
    import json

    from lazyveh_ctrl.cli import main

    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    zeros = {"maneuver": lambda d: d["inputs"]["initial_state"]["v_y"],
             "icr": lambda d: (d["x_0"], d["beta"])}[argv[0]](data)
    assert np.all(np.asarray(zeros) == 0.0)  # the values the issue found as -0.0
    assert _zeros(data) and set(_zeros(data)) == {1.0}


def test_negative_zero_still_appears_in_json_numbers_json(quick_report):
    """The report's numbers.json is written by the same rule: every zero is +0.0."""
    import json

    data = json.loads((quick_report[0].out / "numbers.json").read_text(encoding="utf-8"))
    assert _zeros(data) and set(_zeros(data)) == {1.0}


@pytest.mark.parametrize("make", [
    lambda car: maneuvers.steer_ramp(car, "a", 0.0, 0.02, 2.0),
    lambda car: maneuvers.speed_ramp(car, 10.0, "x", 2.0, 0.01),
    lambda car: laziness_map(car, v_x="a"),
], ids=["steer_ramp", "speed_ramp", "laziness_map"])
def test_api_errors_that_escape_the_hierarchy_ramp_speeds(chapter_car, make):
    """A speed that is not a number is the Maneuver's error, naming v_x and its unit.

    The ramps formatted their description from the raw arguments first: a string
    speed gave a plain ValueError of the format (issue 18).
    """
    with pytest.raises(LazyVehError, match=r"v_x must be numbers in m/s"):
        make(chapter_car)


# -- issue 19 (overheads) ----------------------------------------------------------------
def test_time_grid_is_the_uniform_grid_merged_with_every_breakpoint():
    """The merged grid (a searchsorted merge, not np.union1d + np.isin): every breakpoint,
    every multiple of dt except those within 1e-9 s of a breakpoint, nothing else."""
    rng = np.random.default_rng(19)
    for _ in range(60):
        times = [np.unique(np.concatenate([[0.0], np.round(rng.uniform(0, 5, 4), 2)
                                           + rng.choice([0.0, 3e-10, -3e-10, 4e-3], 4)]))
                 for _ in range(rng.integers(1, 3))]
        mans = [Maneuver(t, np.full(t.size, 20.0), np.zeros(t.size)) for t in times]
        grid = maneuvers.time_grid(mans)
        breaks = np.unique(np.concatenate(times))
        assert np.all(np.diff(grid) > 0) and grid[0] == breaks[0] and grid[-1] == breaks[-1]
        assert np.all(np.isin(breaks, grid))
        uniform = breaks[0] + 0.01 * np.arange(int(round(breaks[-1] / 0.01)) + 1)
        gap = np.min(np.abs(uniform[:, None] - breaks[None, :]), axis=1)
        kept = np.isin(uniform, grid)
        assert np.all(kept | (gap <= 1e-9)) and np.all(~kept[(gap > 0) & (gap <= 1e-9)])
        assert np.all(np.isin(grid, np.concatenate([uniform, breaks])))
