"""follow_road and check_feasibility: engines agree, goals of issue 4, plots."""

import json

import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, roads
from lazyveh_ctrl.errors import InfeasibleRoadError
from lazyveh_ctrl.feasibility import check_feasibility
from lazyveh_ctrl.follow import follow_road
from lazyveh_ctrl.roads import Arc, Clothoid, Line, Road

V2 = 22.0  # the chapter's speed on road 2 [m/s]
#: Steer-rate limit stated for the mismatch goal [rad/s] (5 deg/s at the road wheels).
GOAL_RATE_LIMIT = np.radians(5.0)


@pytest.fixture(scope="module")
def car():
    return Vehicle.from_preset("chapter")


@pytest.fixture(scope="module")
def worse(car):
    return car.replace(cornering_stiffness_rear=0.8 * car.cornering_stiffness_rear,
                       cornering_stiffness_front=1.2 * car.cornering_stiffness_front)


@pytest.fixture(scope="module")
def road2():
    return roads.chapter_road_2()


@pytest.fixture(scope="module")
def short_road():
    # straight, clothoid into an arc and out again: the shape of road 2, 250 m
    return Road([Line(20.0), Clothoid(60.0, 0.0, 0.01), Arc(80.0, 0.01),
                 Clothoid(60.0, 0.01, 0.0), Line(30.0)], name="short")


def test_straight_road_gives_zero_error(car):
    road = Road([Line(300.0)])
    for law in ("static", "preview", "inverse"):
        res = follow_road(car, road, 20.0, law=law)
        assert res.max_cross_track_error < 1e-9
        assert res.max_steer == 0.0
    res = follow_road(car, road, 20.0, law="inverse", feedback="lqr")
    assert res.max_cross_track_error < 1e-9


def test_goal_inverse_on_road_2(car, road2):
    res = follow_road(car, road2, V2, law="inverse")
    assert res.max_cross_track_error <= 0.05
    # the error is the model's small-angle error, not the hold: it does not shrink with dt
    fine = follow_road(car, road2, V2, law="inverse", dt=0.002)
    assert fine.max_cross_track_error == pytest.approx(res.max_cross_track_error, rel=2e-3)
    assert abs(res.final_heading_error) < 1e-6


def test_goal_preview_beats_static_tenfold(car, road2):
    static = follow_road(car, road2, V2, law="static")
    preview = follow_road(car, road2, V2, law="preview")
    assert static.max_cross_track_error >= 10 * preview.max_cross_track_error
    assert static.max_cross_track_error > 1.0  # reported as it is (the chapter: ~1.5 m)


def test_goal_inverse_lqr_under_mismatch(car, worse, road2):
    res = follow_road(car, road2, V2, law="inverse", feedback="lqr", plant=worse)
    assert res.max_cross_track_error <= 0.1
    assert res.max_steer_rate <= GOAL_RATE_LIMIT
    open_loop = follow_road(car, road2, V2, law="inverse", plant=worse)
    assert open_loop.max_cross_track_error > 10.0  # it leaves the road


def test_fast_engine_matches_control_closed_loop(car, worse):
    # Road 2's shape at half the length. python-control's interconnect costs 5 s at
    # rtol 1e-8 and 20 s at 1e-10, where the two agree to about 2e-9 m; at 1e-8 the
    # reference's own error, up to about 1.5e-7 m, bounds the agreement.
    road = Road([Line(10.0), Clothoid(30.0, 0.0, 0.01), Arc(40.0, 0.01),
                 Clothoid(30.0, 0.01, 0.0), Line(15.0)], name="short closed loop")
    fast = follow_road(car, road, V2, law="inverse", feedback="lqr", plant=worse)
    ref = follow_road(car, road, V2, law="inverse", feedback="lqr", plant=worse,
                      engine="control", solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-8})
    np.testing.assert_allclose(fast.cross_track_error, ref.cross_track_error, rtol=0,
                               atol=3e-7)
    np.testing.assert_allclose(fast.delta, ref.delta, rtol=0, atol=3e-7)
    assert fast.max_cross_track_error > 1e-3  # the comparison is not trivially zero


@pytest.mark.parametrize("engine", ["control", "scipy"])
def test_open_loop_engines_agree(car, short_road, engine):
    fast = follow_road(car, short_road, V2, law="inverse")
    other = follow_road(car, short_road, V2, law="inverse", engine=engine)
    np.testing.assert_allclose(fast.cross_track_error, other.cross_track_error, atol=1e-7)


def test_projection_source_close_to_time_source(car, short_road):
    # the static law read at the car's own arc length runs on the RK4 kernel (no
    # feedback): an independent path from the fast engine, and nearly the same law
    a = follow_road(car, short_road, V2, law="static")
    b = follow_road(car, short_road, V2, law="static", s_source="projection")
    assert abs(a.max_cross_track_error - b.max_cross_track_error) < 0.2 * a.max_cross_track_error


def test_batch_matches_single(car, worse, short_road):
    batch = follow_road(car, short_road, V2, law="preview", plant=[car, worse])
    one = follow_road(car, short_road, V2, law="preview", plant=worse)
    assert batch.max_cross_track_error.shape == (2,)
    assert batch.max_cross_track_error[1] == pytest.approx(one.max_cross_track_error, rel=1e-9)
    fb = follow_road(car, short_road, V2, law="inverse", feedback="lqr", plant=[car, worse])
    one = follow_road(car, short_road, V2, law="inverse", feedback="lqr", plant=worse)
    assert fb.max_cross_track_error[1] == pytest.approx(one.max_cross_track_error, rel=1e-9)


def test_response_signals_and_dict(car, road2):
    res = follow_road(car, road2, V2, law="preview")
    out = res.response.outputs
    for name in ("delta", "cross_track_error", "heading_error", "s", "a_y", "X_0", "Y_0"):
        assert out[name].shape == res.time.shape
    d = res.to_dict()
    json.dumps(d)
    for key in ("max_cross_track_error", "rms_cross_track_error", "final_heading_error",
                "max_steer", "max_steer_rate", "max_lateral_acceleration", "feasible",
                "warnings"):
        assert key in d
    assert d["max_cross_track_error"] == res.max_cross_track_error
    assert res.rms_cross_track_error < res.max_cross_track_error


def test_initial_state_on_road_in_steady_state(car):
    road = roads.chapter_road_1()
    res = follow_road(car, road, 15.0, law="inverse")
    assert abs(res.cross_track_error[0]) < 1e-9
    # at the tangent speed (15 m/s) the side slip is zero: body and course agree
    body = follow_road(car, road, 15.0, law="inverse", initial_heading="body")
    assert body.max_cross_track_error == pytest.approx(res.max_cross_track_error, abs=1e-6)


def test_feasibility_road_2(car, road2):
    rep = check_feasibility(car, road2, V2)
    assert rep.feasible and rep.warnings == []
    assert rep.max_speed == pytest.approx(np.sqrt(0.5 * 9.81 * 100.0), rel=1e-9)
    assert rep.max_lateral_acceleration == pytest.approx(V2**2 / 100.0, rel=1e-9)
    assert rep.curvature_continuous and rep.icr_within_map
    json.dumps(rep.to_dict())
    for key in ("max_speed", "max_steer", "max_steer_rate", "max_lateral_acceleration",
                "feasible", "warnings"):
        assert key in rep.to_dict()


def test_feasibility_too_fast(car, road2):
    rep = check_feasibility(car, road2, 25.0)
    assert not rep.feasible
    assert any("a_y" in w for w in rep.warnings)
    with pytest.raises(InfeasibleRoadError, match="a_y"):
        follow_road(car, road2, 25.0)
    res = follow_road(car, road2, 25.0, check=False)
    assert res.feasibility.feasible is False


def test_feasibility_curvature_jump(car):
    with pytest.warns(Warning):
        road = Road([Line(50.0), Arc(100.0, 0.01)])
    rep = check_feasibility(car, road, 15.0)
    assert not rep.curvature_continuous and not rep.feasible
    assert rep.max_curvature_jump == pytest.approx(0.01)
    assert any("jumps" in w for w in rep.warnings)


def test_feasibility_steer_rate_limit(car, road2):
    rep = check_feasibility(car, road2, V2, delta_rate_max=1e-3)
    assert not rep.feasible and any("rate" in w for w in rep.warnings)


def test_feasibility_above_critical_speed():
    over = Vehicle.from_preset("oversteer-demo")
    road = Road([Line(100.0), Clothoid(100.0, 0.0, 1e-4), Arc(50.0, 1e-4)])
    rep = check_feasibility(over, road, 40.0)
    assert not rep.feasible and any("critical" in w for w in rep.warnings)


def test_bad_arguments(car, road2):
    with pytest.raises(ValueError, match="law"):
        follow_road(car, road2, V2, law="magic")
    with pytest.raises(ValueError, match="feedback"):
        follow_road(car, road2, V2, feedback="pid")
    with pytest.raises(ValueError, match="a_y_max"):
        check_feasibility(car, road2, V2, a_y_max=-1.0)


def test_road_plots_run_headless(car, road2):
    import matplotlib

    matplotlib.use("Agg")
    from lazyveh_ctrl.plotting import roads as rp

    r1 = roads.chapter_road_1()
    res = follow_road(car, r1, 20.0, check=False)
    assert rp.plot_clothoid().artists
    assert rp.plot_road_following(res).artists
    assert rp.plot_sideslip_detail(res).artists
    runs = [follow_road(car, r1, v, check=False) for v in (10.0, 15.0, 20.0)]
    assert rp.plot_speed_effect(runs).artists
    laws = [follow_road(car, road2, V2, law=law) for law in ("static", "preview", "inverse")]
    assert rp.plot_cross_track_error(laws).artists


def test_newton_projection_matches_sampled_window(road2):
    from lazyveh_ctrl.core import geometry

    rng = np.random.default_rng(4)
    s = np.linspace(-5.0, road2.length + 5.0, 4001)
    smp = road2.evaluate(s)
    d = rng.uniform(-3.0, 3.0, s.size)
    px, py = smp.x - d * np.sin(smp.heading), smp.y + d * np.cos(smp.heading)
    guess = s + rng.uniform(-2.0, 2.0, s.size)
    near = geometry.project_near(road2.pieces, px, py, guess)
    ref = road2.project(px, py, s_guess=guess)
    np.testing.assert_allclose(near[0], ref.s, atol=1e-9)
    np.testing.assert_allclose(near[1], ref.lateral_offset, atol=1e-9)
    inside = (s >= 0.0) & (s <= road2.length)
    np.testing.assert_allclose(near[1][inside], d[inside], atol=1e-9)
    # far from the road (beyond half the smallest radius) it falls back to the window search
    far = geometry.project_near(road2.pieces, px + 80.0, py, guess)
    ref = road2.project(px + 80.0, py, s_guess=guess)
    np.testing.assert_allclose(far[1], ref.lateral_offset, atol=1e-9)


def test_numpy_batch_path_matches_float_path(car, worse, short_road):
    # more plants than closedloop._SCALAR_BATCH run on the numpy RK4, fewer on floats:
    # two code paths of the same scheme
    from lazyveh_ctrl.core import closedloop

    n = closedloop._SCALAR_BATCH + 1
    batch = follow_road(car, short_road, V2, law="inverse", feedback="lqr",
                        plant=[car] * (n - 1) + [worse])
    one = follow_road(car, short_road, V2, law="inverse", feedback="lqr", plant=worse)
    np.testing.assert_allclose(batch.cross_track_error[-1], one.cross_track_error, atol=1e-12)
    np.testing.assert_allclose(batch.delta[-1], one.delta, atol=1e-12)
    assert one.max_cross_track_error > 1e-4
