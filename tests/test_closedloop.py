"""The one closed-loop kernel (core.closedloop): metrics-only mode against the full mode.

The full mode keeps the time series and is measured afterwards by the exact
projection on the road (``track_errors``); the metrics-only mode keeps nothing
and measures each sample on the fly by closed forms of the road near the
reference point. Both run the same integration, so they must agree to
round-off: 1e-12 here, where the closed forms are exact to about 1e-14.
"""

import math

import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, roads, steering
from lazyveh_ctrl.core import closedloop
from lazyveh_ctrl.core.closedloop import (
    LOCAL_OFFSET_RANGE,
    FollowMetrics,
    closed_loop_metrics,
    closed_loop_setup,
    simulate_closed_loop,
    stage_times,
    track_errors,
)
from lazyveh_ctrl.core.model import lateral_acceleration
from lazyveh_ctrl.errors import CurvatureDiscontinuityWarning, ManeuverError, OperatingPointError
from lazyveh_ctrl.follow import FollowOptions, prepare_follow, run_follow
from lazyveh_ctrl.roads import Arc, Clothoid, Line, Road

CAR = Vehicle.from_preset("chapter")
V = 22.0
FIELDS = ("mass", "a1", "a2", "yaw_inertia", "cornering_stiffness_front",
          "cornering_stiffness_rear")


def _plants(n, spread, seed):
    rng = np.random.default_rng(seed)
    return CAR.params * (1.0 + spread * rng.uniform(-1.0, 1.0, (n, 6)))


def _full_mode_metrics(setup, params, x0):
    states, delta = simulate_closed_loop(setup, params, x0)
    _, e, he = track_errors(setup.pieces, setup.v_x, setup.timepts, states[:, 2],
                            states[:, 3], states[:, 4])
    a_y = lateral_acceleration(np.atleast_2d(params)[:, None, :], setup.v_x, states[:, 0],
                               states[:, 1], delta)
    return FollowMetrics.from_series(setup.timepts, e, he, delta, a_y), states


def _assert_metrics_equal(a, b, atol=1e-12):
    for f in FIELDS_METRICS:
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=atol, err_msg=f)


FIELDS_METRICS = ("max_cross_track_error", "rms_cross_track_error", "final_heading_error",
                  "max_delta", "max_delta_rate", "max_a_y")


def test_metrics_only_mode_matches_full_mode_on_road_2():
    # road 2: lines, clothoids and an arc; the LQR loop under mismatch (the Monte Carlo
    # case), on a 0.02 s grid (both modes run the same steps; a batch costs per step)
    setup = prepare_follow(CAR, roads.chapter_road_2(), V,
                           FollowOptions(law="inverse", feedback="lqr", dt=0.02))
    params = _plants(12, 0.2, 5)
    x0 = setup.initial_errors(params)
    fast = closed_loop_metrics(setup.kernel, params, x0)
    full, _ = _full_mode_metrics(setup.kernel, params, x0)
    _assert_metrics_equal(fast, full)
    assert np.min(fast.max_cross_track_error) > 1e-4  # not trivially zero


def test_metrics_only_mode_matches_full_mode_off_the_local_range():
    # open loop through the kernel (zero gain, the law read at the car's own arc length):
    # the static law leaves this road by metres, and the along-track offset passes
    # LOCAL_OFFSET_RANGE, so those samples take the exact projection
    # LOCAL_OFFSET_RANGE (2 m) on 300 to 370 samples of 220 m, up to 2.9 and 3.9 m
    road = Road([Line(20.0), Clothoid(40.0, 0.0, 0.01), Arc(100.0, 0.01),
                 Clothoid(40.0, 0.01, 0.0), Line(20.0)], name="open")
    setup = prepare_follow(CAR, road, V, FollowOptions(law="static", s_source="projection"))
    params = CAR.params * np.array([[1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
                                    [1.05, 1.0, 1.0, 1.05, 1.0, 1.0]])
    x0 = setup.initial_errors(params)
    fast = closed_loop_metrics(setup.kernel, params, x0)
    full, states = _full_mode_metrics(setup.kernel, params, x0)
    _assert_metrics_equal(fast, full)
    # the along-track offset exceeds the local range, for both plants
    k = setup.kernel
    c, s = np.cos(k.road_heading), np.sin(k.road_heading)
    e_x = (states[:, 2] - k.road_x) * c + (states[:, 3] - k.road_y) * s
    assert np.all(np.max(np.abs(e_x), axis=1) > LOCAL_OFFSET_RANGE)
    assert np.all(fast.max_cross_track_error > 1.0)


def test_metrics_only_mode_matches_full_mode_on_lines_and_arcs():
    # the closed form of the offset from a circle (and a line), with curvature jumps at joins
    with pytest.warns(CurvatureDiscontinuityWarning, match="curvature jumps"):
        road = Road([Line(30.0), Arc(90.0, 0.008), Line(20.0), Arc(70.0, -0.01), Line(30.0)],
                    name="arcs")
    setup = prepare_follow(CAR, road, V, FollowOptions(law="static", feedback="lqr",
                                                       check=False))
    params = _plants(5, 0.2, 9)
    x0 = setup.initial_errors(params)
    _assert_metrics_equal(closed_loop_metrics(setup.kernel, params, x0),
                          _full_mode_metrics(setup.kernel, params, x0)[0])


def test_a_plant_gives_the_same_trajectory_alone_and_in_any_batch():
    # one plant runs on Python floats, a batch on arrays: the same IEEE operations. Road
    # 2's pieces over 125 m (a batch costs per time step: about 0.8 CPU-s a run on road 2)
    road = Road([Line(10.0), Clothoid(30.0, 0.0, 0.01), Arc(40.0, 0.01),
                 Clothoid(30.0, 0.01, 0.0), Line(15.0)], name="road 2's pieces")
    setup = prepare_follow(CAR, road, V, FollowOptions(law="inverse", feedback="lqr"))
    params = _plants(7, 0.2, 3)
    x0 = setup.initial_errors(params)
    states, delta = simulate_closed_loop(setup.kernel, params, x0)
    one_states, one_delta = simulate_closed_loop(setup.kernel, params[4], x0[4])
    np.testing.assert_array_equal(states[4], one_states[0])
    np.testing.assert_array_equal(delta[4], one_delta[0])
    fast = closed_loop_metrics(setup.kernel, params, x0)
    alone = closed_loop_metrics(setup.kernel, params[4:5], x0[4:5])
    for f in FIELDS_METRICS:
        assert getattr(fast, f)[4] == getattr(alone, f)[0], f
    assert fast.max_cross_track_error[4] > 1e-4  # not trivially zero


def test_straight_line_exact():
    line = Road([Line(200.0)])
    t = np.linspace(0.0, 10.0, 101)
    setup = closed_loop_setup(line.pieces, 20.0, t, np.zeros(t.size),
                              steering.lqr_schedule(CAR).gain(20.0))
    states, delta = simulate_closed_loop(setup, CAR.params, np.zeros(5))
    np.testing.assert_array_equal(states[0, 2], 20.0 * t)
    np.testing.assert_array_equal(states[0, [0, 1, 3, 4]], 0.0)
    np.testing.assert_array_equal(delta, 0.0)


def test_full_mode_series_are_the_follow_road_series():
    # run_follow on the fast engine is this kernel: same states, same steer
    setup = prepare_follow(CAR, roads.chapter_road_1(), 20.0,
                           FollowOptions(law="static", feedback="lqr", check=False))
    res = run_follow(setup)
    states, delta = simulate_closed_loop(setup.kernel, CAR.params,
                                         setup.initial_errors(CAR.params[None]))
    np.testing.assert_array_equal(np.asarray(res.response.states), states[0])
    np.testing.assert_array_equal(res.delta, delta[0])


def test_stage_times():
    tf = stage_times([0.0, 0.1, 0.3], substeps=2)
    np.testing.assert_allclose(tf, [0.0, 0.025, 0.05, 0.075, 0.1, 0.15, 0.2, 0.25, 0.3],
                               rtol=0, atol=1e-16)
    with pytest.raises(ManeuverError, match="substeps"):
        stage_times([0.0, 1.0], substeps=0)
    with pytest.raises(TypeError, match="substeps"):
        stage_times([0.0, 1.0], substeps=1.5)
    with pytest.raises(ManeuverError, match="strictly increasing"):
        stage_times([0.0, 1.0, 1.0])


def test_bad_inputs():
    line = Road([Line(100.0)])
    t = np.linspace(0.0, 5.0, 11)
    with pytest.raises(OperatingPointError, match="v_x"):
        closed_loop_setup(line.pieces, 0.0, t, np.zeros(t.size))
    with pytest.raises(ManeuverError, match="delta_ff"):
        closed_loop_setup(line.pieces, 20.0, t, np.zeros(3))
    with pytest.raises(ManeuverError, match="gain"):
        closed_loop_setup(line.pieces, 20.0, t, np.zeros(t.size), np.zeros(3))
    with pytest.raises(ManeuverError, match="error_ref"):
        closed_loop_setup(line.pieces, 20.0, t, np.zeros(t.size), None, np.zeros((4, 3)))
    setup = closed_loop_setup(line.pieces, 20.0, t, np.zeros(t.size))
    with pytest.raises(ManeuverError, match="x0"):
        simulate_closed_loop(setup, CAR.params, np.zeros(4))
    with pytest.raises(ManeuverError, match="params"):
        closed_loop_metrics(setup, CAR.params[:5], np.zeros(5))


def test_metrics_squeeze_and_json():
    m = FollowMetrics.from_series([0.0, 1.0, 2.0], [0.0, 0.3, -0.4], [0.0, 0.1, 0.2],
                                  [0.0, 0.01, 0.0], [0.0, 1.0, 2.0])
    assert m.max_cross_track_error.shape == (1,) and len(m) == 1
    assert m.max_cross_track_error[0] == 0.4
    # trapezoid by hand: (0.3^2/2 + (0.3^2 + 0.4^2)/2) / 2
    assert m.rms_cross_track_error[0] == pytest.approx(np.sqrt((0.045 + 0.125) / 2.0),
                                                       rel=1e-15)
    assert m.max_delta_rate[0] == pytest.approx(0.01)
    assert m.squeezed("max_delta", None, multi_trace=False) == 0.01
    assert m.squeezed("max_delta", False, multi_trace=False).shape == (1,)
    assert m.to_dict()["final_heading_error"] == [0.2]
    assert closedloop.ERROR_STATES == ("e_y", "e_y_dot", "e_psi", "e_psi_dot")


def test_the_reference_ends_on_the_road():
    # 22 (800/22) rounds to 800 + 1 ulp: past the end the road's tangent extension has no
    # curvature, and the yaw-rate reference v_x kappa_r would drop to 0 in the last stage
    road = roads.chapter_road_1()
    t_end = road.length / V
    assert V * t_end > road.length  # the case that jumped
    t = np.linspace(0.0, t_end, 11)
    setup = closed_loop_setup(road.pieces, V, t, np.zeros(t.size), gain=np.ones(4))
    k_end = float(road.curvature(road.length))
    assert k_end == 0.0125
    np.testing.assert_array_equal(setup.yaw_rate_ref[-3:], V * k_end)
    assert setup.s_ref[-1] == road.length and setup.road_kappa[-1] == k_end


# -- issue 18: a stiff but valid plant on the fast closed-loop kernel ------------------------
def _tiny_stiff_car():
    """A tiny, very stiff car inside PARAMETER_RANGES: lateral modes at ~1e4 1/s at 22 m/s."""
    from lazyveh_ctrl.vehicle import PARAMETER_RANGES

    low = {f: PARAMETER_RANGES[f][0] for f in ("mass", "a1", "a2", "yaw_inertia")}
    high = {f: PARAMETER_RANGES[f][1] for f in ("cornering_stiffness_front",
                                                 "cornering_stiffness_rear")}
    return Vehicle(**low, **high, name="tiny")


#: max |a_y| [m/s^2] of the tiny car under the chapter car's inverse + LQR law on the
#: 12 m road below at 22 m/s, by follow_road(engine="control") with solve_ivp_kwargs=
#: dict(method="Radau", rtol=1e-10, atol=1e-12): python-control on the interconnected
#: closed loop, an implicit solver, 57 CPU-s (so not rerun here).
TINY_MAX_A_Y_RADAU = 7.20235499


def test_a_stiff_but_valid_plant_on_the_fast_closed_loop_kernel():
    """The kernel takes as many RK4 steps as the plant's fastest mode under the feedback
    needs (the setup knows the plant), or refuses; it never returns a blown-up run."""
    from lazyveh_ctrl import Tire, follow_road

    chapter, tiny = Vehicle.from_preset("chapter"), _tiny_stiff_car()
    road = Road([Line(2.0), Clothoid(4.0, 0.0, 0.01), Arc(6.0, 0.01)], name="short")
    v = 22.0
    opts = dict(law="inverse", feedback="lqr")
    rate = float(closedloop.fastest_rate(tiny.params, v, steering.lqr_schedule(chapter)
                                         .gain(v))[0])
    assert 2.0e4 < rate < 2.2e4  # the tiny car under the chapter car's LQR gain
    res = follow_road(chapter, road, v, plant=tiny, **opts)
    # before: every metric nan and "left the road"; now python-control's implicit solver's
    assert res.metrics.max_a_y[0] == pytest.approx(TINY_MAX_A_Y_RADAU, rel=1e-8)
    assert not res.left_road() and res.metrics.max_cross_track_error[0] < 0.12
    setup = prepare_follow(chapter, road, v, FollowOptions(**opts), plant=tiny)
    h = float(np.max(np.diff(setup.timepts)))  # 0.0099 s: 55 steps over 0.545 s
    assert setup.kernel.substeps == math.ceil(h * rate / closedloop.RK4_STABLE_STEP)
    assert setup.options.substeps == 2
    # the Fiala tire is the linear one at small slips: within 1 % of it, and not the
    # friction limit mu g = 8.83 m/s^2 that the blown-up run reported (a shorter, gentler
    # road: the tiny car's slips stay far below the sliding slip)
    ramp = Road([Line(1.0), Clothoid(2.0, 0.0, 0.002)], name="ramp")
    lin = follow_road(chapter, ramp, v, plant=tiny, **opts).metrics.max_a_y[0]
    fiala = follow_road(chapter, ramp, v, plant=tiny.replace(tire=Tire("fiala", mu=0.9)),
                        **opts).metrics.max_a_y[0]
    assert 0 < fiala < 0.9 * 9.81 and fiala == pytest.approx(lin, rel=0.01), (fiala, lin)
    # prepared for the chapter car alone (2 substeps), the tiny plant is refused, not run
    nominal = prepare_follow(chapter, road, v, FollowOptions(**opts))
    assert nominal.kernel.substeps == 2
    with pytest.raises(ManeuverError, match=r"plant 0's lateral modes under the feedback reach "
                                            r"2\.1\de\+04 1/s: the closed-loop kernel's RK4 steps"
                                            r" of 0\.00496 s would blow up \(stable up to "
                                            r"9\.37e-05 s, 106 substeps\)"):
        closedloop.closed_loop_metrics(nominal.kernel, tiny.params,
                                       nominal.initial_errors(tiny.params))


def test_a_stiff_but_valid_plant_on_the_fast_closed_loop_kernel_within_memory():
    """The substeps a stiff plant needs are bounded by the memory rule before the stages are
    made (and by the work limit, MAX_INTERNAL_STEPS, the fast engine's)."""
    from lazyveh_ctrl.errors import ResultSizeError

    tiny = _tiny_stiff_car()
    t = np.linspace(0.0, 400.0, 40001)  # 400 s at 0.01 s
    assert closedloop.stable_substeps(tiny.params, 22.0, None, t[:101], 2) == 46
    # at 11 m/s the plant's fastest pole is 1.82e4 1/s: 91 substeps of 0.01 s / 91
    rate = float(closedloop.fastest_rate(tiny.params, 11.0)[0])
    assert math.ceil(0.01 * rate / closedloop.RK4_STABLE_STEP) == 91
    assert (2 * 91 * 40000 + 1) * closedloop.STAGE_BYTES / 2**30 == pytest.approx(1.63, abs=5e-3)
    with pytest.raises(ResultSizeError, match=r"the closed-loop kernel's stages would hold "
                                              r"1\.63 GiB \(7\.28e\+06 stages x 240 B: 91 RK4 "
                                              r"steps per sample for lateral modes at 1\.82e\+04 "
                                              r"1/s\), above the memory limit"):
        closedloop.stable_substeps(tiny.params, 11.0, None, t, 2)
