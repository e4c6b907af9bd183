"""follow_road: engines agree, goals of issue 4, options, plots (road check: test_feasibility)."""

import json

import control as ct
import numpy as np
import pytest
from reference import global_frame_rhs
from scipy.integrate import solve_ivp

from lazyveh_ctrl import Vehicle, roads
from lazyveh_ctrl.core import geometry
from lazyveh_ctrl.errors import (
    ManeuverError,
    OperatingPointError,
    OptionError,
)
from lazyveh_ctrl.feasibility import Limits, check_feasibility
from lazyveh_ctrl.follow import (
    FollowOptions,
    follow_options,
    follow_road,
    prepare_follow,
    road_timepts,
    run_follow,
)
from lazyveh_ctrl.plant import lateral_plant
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
def road2_laws(car, road2):
    """The three feed-forward laws on road 2 at 22 m/s, run once for four tests."""
    return {law: follow_road(car, road2, V2, law=law) for law in ("static", "preview",
                                                                 "inverse")}


@pytest.fixture(scope="module")
def short_road():
    # straight, clothoid into an arc and out again: the shape of road 2, 250 m
    return Road([Line(20.0), Clothoid(60.0, 0.0, 0.01), Arc(80.0, 0.01),
                 Clothoid(60.0, 0.01, 0.0), Line(30.0)], name="short")


def _s_kappa(car, v_x):
    """S_kappa by python-control's DC gain of the state-space plant (an independent path)."""
    g = lateral_plant(car, v_x)
    return float(np.ravel(ct.dcgain(g))[g.output_labels.index("kappa")])


def _a_y(car, v_x, v_y, r, delta):
    """Eq. (1.69) from the chapter: m a_y = C_beta v_y / v_x + C_r r + C_delta delta."""
    c1, c2 = car.cornering_stiffness_front, car.cornering_stiffness_rear
    return (-(c1 + c2) * v_y / v_x + (car.a2 * c2 - car.a1 * c1) * r / v_x + c1 * delta) / car.mass


def _global_icr(v_x, v_y, r, x, y, psi):
    """Eqs. (1.41)-(1.42), (1.46)-(1.47): x_0 = -R sin beta, y_0 = R cos beta, rotated by psi."""
    radius, beta = v_x / r, v_y / v_x
    x0, y0 = -radius * np.sin(beta), radius * np.cos(beta)
    return x + x0 * np.cos(psi) - y0 * np.sin(psi), y + x0 * np.sin(psi) + y0 * np.cos(psi)


def test_straight_road_gives_zero_error(car):
    road = Road([Line(100.0)])
    for law in ("static", "preview", "inverse"):
        res = follow_road(car, road, 20.0, law=law)
        assert res.max_cross_track_error < 1e-9
        assert res.max_delta == 0.0
    res = follow_road(car, road, 20.0, law="inverse", feedback="lqr")
    assert res.max_cross_track_error < 1e-9


def test_goal_inverse_on_road_2(car, road2, road2_laws):
    res = road2_laws["inverse"]
    assert res.max_cross_track_error <= 0.05
    # the error is the model's small-angle error, not the hold: it does not shrink with dt
    fine = follow_road(car, road2, V2, law="inverse", dt=0.002)
    assert fine.max_cross_track_error == pytest.approx(res.max_cross_track_error, rel=2e-3)
    assert abs(res.final_heading_error) < 1e-6


def test_goal_preview_beats_static_tenfold(road2_laws):
    static, preview = road2_laws["static"], road2_laws["preview"]
    assert static.max_cross_track_error >= 10 * preview.max_cross_track_error
    assert static.max_cross_track_error > 1.0  # reported as it is (the chapter: ~1.5 m)


def test_goal_inverse_lqr_under_mismatch(car, worse, road2):
    res = follow_road(car, road2, V2, law="inverse", feedback="lqr", plant=worse)
    assert res.max_cross_track_error <= 0.1
    assert res.max_delta_rate <= GOAL_RATE_LIMIT
    open_loop = follow_road(car, road2, V2, law="inverse", plant=worse)
    assert open_loop.max_cross_track_error > 10.0  # it leaves the road


#: Road 2's shape at half the length of ``short_road``: for python-control's engine,
#: whose cost grows with the run's length, and the batch runs of the kernel (a batch
#: costs per time step, whatever its size).
HALF_SHORT = Road([Line(10.0), Clothoid(30.0, 0.0, 0.01), Arc(40.0, 0.01),
                   Clothoid(30.0, 0.01, 0.0), Line(15.0)], name="half short")


#: The same pieces again at half the length (62.5 m): for the closed loop on python-control,
#: whose cost is its interconnection's, about 1 ms per right-hand side.
QUARTER_SHORT = Road([Line(5.0), Clothoid(15.0, 0.0, 0.01), Arc(20.0, 0.01),
                      Clothoid(15.0, 0.01, 0.0), Line(7.5)], name="quarter short")


def test_fast_engine_matches_control_closed_loop(car, worse):
    # python-control's interconnect costs 9 CPU-s by DOP853 at rtol 1e-8 and 20 s at
    # 1e-10, where the two agree to about 2e-9 m. The held inputs kink at every sample,
    # where a high order does not pay: RK45 at 1e-9 costs half of DOP853 at 1e-8, and its
    # own error, up to about 1e-7 m (4e-8 m for DOP853 at 1e-8), bounds the agreement.
    road = QUARTER_SHORT
    fast = follow_road(car, road, V2, law="inverse", feedback="lqr", plant=worse)
    ref = follow_road(car, road, V2, law="inverse", feedback="lqr", plant=worse,
                      engine="control",
                      solve_ivp_kwargs={"method": "RK45", "rtol": 1e-9, "atol": 1e-9})
    np.testing.assert_allclose(fast.cross_track_error, ref.cross_track_error, rtol=0,
                               atol=3e-7)
    np.testing.assert_allclose(fast.delta, ref.delta, rtol=0, atol=3e-7)
    assert fast.max_cross_track_error > 1e-3  # the comparison is not trivially zero


@pytest.mark.parametrize("engine", ["control", "scipy"])
def test_open_loop_engines_agree(car, engine):
    # on HALF_SHORT they agree to 8e-10 m (at python-control's tolerance 1e-10), at
    # dt = 0.01, 0.05 and 0.1 s: the engines hold the steer alike. python-control's
    # solve_ivp runs across the samples, where the held steer kinks: at 0.1 s it costs a
    # sixth of its cost at 0.01 s
    fast = follow_road(car, HALF_SHORT, V2, law="inverse", dt=0.1)
    assert fast.max_cross_track_error > 1e-3  # the comparison is not trivially zero
    other = follow_road(car, HALF_SHORT, V2, law="inverse", engine=engine, dt=0.1)
    np.testing.assert_allclose(fast.cross_track_error, other.cross_track_error, atol=1e-7)


def test_projection_source_matches_an_independent_integration(car, short_road):
    # The static law read at the car's own arc length s* = v_x t + e_x / (1 - kappa e_y)
    # runs on the RK4 kernel. The reference is DOP853 at 1e-11 in the global frame with
    # the law written out here (S_kappa from python-control's DC gain); it is converged
    # (the same to 1e-10 m with max_step 0.05, 0.01 and 0.002 s). The law has slope kinks
    # where s* crosses a join, at times the grid does not hold (it holds v_x t = s_j), so
    # on those steps RK4 loses its order: 1.6e-6 m measured at dt = 0.01 s, against
    # 0.2 m between the two arc-length sources. 5e-6 m bounds it.
    v = V2
    proj = follow_road(car, short_road, v, law="static", s_source="projection")
    g = lateral_plant(car, v)
    a, b = g.A, g.B[:, 0]
    s_kappa = _s_kappa(car, v)

    pieces = short_road.pieces

    def rhs(t, x):
        # the road's geometry by the core's evaluate (Road.evaluate's input checks cost
        # three times the evaluation, per call of the integrator)
        big_x, big_y = x[2], x[3]
        ref_x, ref_y, heading, kappa = geometry.evaluate(pieces, v * t)
        c, s = np.cos(heading), np.sin(heading)
        e_x = (big_x - ref_x) * c + (big_y - ref_y) * s
        e_y = -(big_x - ref_x) * s + (big_y - ref_y) * c
        s_star = v * t + e_x / (1.0 - kappa * e_y)
        delta = float(geometry.evaluate(pieces, np.clip(s_star, 0.0, short_road.length))[3]) \
            / s_kappa
        return global_frame_rhs(a, b, v, delta, x)

    t = proj.time
    sol = solve_ivp(rhs, (t[0], t[-1]), np.asarray(proj.response.states)[:, 0],
                    method="DOP853", rtol=1e-11, atol=1e-11, t_eval=t)
    ref = short_road.project(sol.y[2], sol.y[3], s_guess=v * t)
    np.testing.assert_allclose(proj.cross_track_error, ref.lateral_offset, rtol=0, atol=5e-6)
    time_source = follow_road(car, short_road, v, law="static")
    assert abs(time_source.max_cross_track_error - proj.max_cross_track_error) > 0.1


def test_batch_matches_single(car, worse):
    # on HALF_SHORT: the batch and the single runs cost per time step
    batch = follow_road(car, HALF_SHORT, V2, law="preview", plant=[car, worse])
    one = follow_road(car, HALF_SHORT, V2, law="preview", plant=worse)
    assert batch.max_cross_track_error.shape == (2,)
    assert batch.max_cross_track_error[1] == pytest.approx(one.max_cross_track_error, rel=1e-9)
    fb = follow_road(car, HALF_SHORT, V2, law="inverse", feedback="lqr", plant=[car, worse])
    one = follow_road(car, HALF_SHORT, V2, law="inverse", feedback="lqr", plant=worse)
    assert fb.max_cross_track_error[1] == pytest.approx(one.max_cross_track_error, rel=1e-9)


def test_response_signals_and_dict(car, road2, road2_laws):
    # every signal and metric against an independent computation from the states
    res = road2_laws["preview"]
    out = res.response.outputs
    t = res.time
    v_y, r, x, y, psi = (np.asarray(res.response.states[k]) for k in ("v_y", "r", "X", "Y", "psi"))
    tau = res.feedforward.preview_time
    assert tau > 0
    # the preview law, eq. (1.40) read ahead by tau
    delta = road2.curvature(np.clip(V2 * (t + tau), 0.0, road2.length)) / _s_kappa(car, V2)
    np.testing.assert_allclose(out["delta"], delta, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(out["a_y"], _a_y(car, V2, v_y, r, delta), rtol=1e-12,
                               atol=1e-12)
    turning = r != 0
    x_0, y_0 = _global_icr(V2, v_y[turning], r[turning], x[turning], y[turning],
                           psi[turning])
    np.testing.assert_allclose(np.asarray(out["X_0"])[turning], x_0, rtol=1e-9)
    np.testing.assert_allclose(np.asarray(out["Y_0"])[turning], y_0, rtol=1e-9)
    # the projection: the sampled-window search of Road.project, not the Newton one used
    proj = road2.project(x, y, s_guess=V2 * t, psi=psi)
    np.testing.assert_allclose(out["cross_track_error"], proj.lateral_offset, atol=1e-9)
    np.testing.assert_allclose(out["s"], proj.s, atol=1e-9)
    np.testing.assert_allclose(out["heading_error"], proj.heading_error, atol=1e-9)
    np.testing.assert_allclose(out["s_ref"], V2 * t, rtol=1e-15)
    np.testing.assert_allclose(out["kappa_road"], road2.curvature(proj.s), atol=1e-12)
    d = json.loads(json.dumps(res.to_dict()))
    e = proj.lateral_offset
    expected = {
        "max_cross_track_error": np.max(np.abs(e)),
        "rms_cross_track_error": np.sqrt(np.sum(np.diff(t) * (e[1:] ** 2 + e[:-1] ** 2) / 2)
                                         / t[-1]),
        "final_heading_error": proj.heading_error[-1],
        "max_delta": np.max(np.abs(delta)),
        "max_delta_rate": np.max(np.abs(np.diff(delta) / np.diff(t))),
        "max_a_y": np.max(np.abs(_a_y(car, V2, v_y, r, delta))),
    }
    for key, value in expected.items():
        assert d[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key
        assert getattr(res, key) == d[key], key
    assert d["law"] == "preview" and d["feedback"] == "none" and d["v_x"] == V2
    assert d["preview_time"] == tau and d["feasible"] is True and d["warnings"] == []
    assert res.rms_cross_track_error < res.max_cross_track_error


def test_initial_state_on_road_in_steady_state(car):
    road = roads.chapter_road_1()
    res = follow_road(car, road, 15.0, law="inverse")
    assert abs(res.cross_track_error[0]) < 1e-9
    # at the tangent speed (15 m/s) the side slip is zero: body and course agree
    body = follow_road(car, road, 15.0, law="inverse", initial_heading="body")
    assert body.max_cross_track_error == pytest.approx(res.max_cross_track_error, abs=1e-6)


def test_bad_arguments(car, road2):
    with pytest.raises(OptionError, match="law must be one of 'static', 'preview', 'inverse'; "
                                          "got 'magic'"):
        follow_road(car, road2, V2, law="magic")
    with pytest.raises(OptionError, match="feedback must be one of None, 'lqr', 'mpc'; got 'pid'"):
        follow_road(car, road2, V2, feedback="pid")
    with pytest.raises(OptionError, match="engine must be one of"):
        follow_road(car, road2, V2, engine="euler")
    with pytest.raises(OptionError, match="initial_heading must be one of 'course', 'body'"):
        follow_road(car, road2, V2, initial_heading="sideways")
    with pytest.raises(OptionError, match="s_source must be one of 'time', 'projection'"):
        follow_road(car, road2, V2, s_source="gps")
    with pytest.raises(OptionError, match="lag must be one of 'path', 'yaw'"):
        follow_road(car, road2, V2, law="preview", lag="roll")
    with pytest.raises(OptionError, match="bryson key must be one of .*; got 'e_z'"):
        follow_road(car, road2, V2, feedback="lqr", bryson={"e_z": 0.1})
    with pytest.raises(OptionError, match="s_source with law 'inverse' must be one of 'time'"):
        follow_road(car, road2, V2, law="inverse", s_source="projection")
    with pytest.raises(OptionError, match="engine in closed loop must be one of 'fast', "
                                          "'control'; got 'scipy'"):
        follow_road(car, road2, V2, feedback="lqr", engine="scipy")
    with pytest.raises(OptionError, match="feedback with engine 'control'"):
        follow_road(car, road2, V2, s_source="projection", engine="control")
    with pytest.raises(OperatingPointError, match="a_y_max must be finite and > 0 m/s"):
        check_feasibility(car, road2, V2, a_y_max=-1.0)
    with pytest.raises(OperatingPointError, match="delta_max"):
        follow_road(car, road2, V2, delta_max=0.0)
    with pytest.raises(ManeuverError, match="dt must be finite and > 0 s"):
        follow_road(car, road2, V2, dt=-0.01)
    with pytest.raises(ManeuverError, match="substeps"):
        follow_road(car, road2, V2, feedback="lqr", substeps=0)
    with pytest.raises(TypeError, match="plant"):
        follow_road(car, road2, V2, plant="worse")


def test_options_are_the_keywords(car, worse):
    opts = FollowOptions(law="inverse", feedback="lqr", limits=Limits(a_y_max=4.9),
                         bryson={"e_y": 0.05})
    assert follow_options(law="inverse", feedback="lqr", a_y_max=4.9,
                          bryson={"e_y": 0.05}) == opts
    a = follow_road(car, HALF_SHORT, V2, plant=worse, options=opts)
    b = follow_road(car, HALF_SHORT, V2, law="inverse", feedback="lqr", plant=worse,
                    a_y_max=4.9, bryson={"e_y": 0.05})
    np.testing.assert_array_equal(a.cross_track_error, b.cross_track_error)
    assert a.options == b.options == opts
    assert a.feasibility.limits["a_y_max"] == 4.9
    # run_follow on a prepared setup is follow_road
    c = run_follow(prepare_follow(car, HALF_SHORT, V2, opts), worse)
    np.testing.assert_array_equal(c.delta, a.delta)
    with pytest.raises(TypeError, match="unknown follow option"):
        follow_options(colour="red")
    with pytest.raises(TypeError, match="unknown follow option"):
        follow_road(car, HALF_SHORT, V2, colour="red")


def test_follow_options_is_the_one_home_of_the_defaults():
    import inspect

    sig = inspect.signature(follow_road)
    named = [p for p in sig.parameters.values() if p.kind is not p.VAR_KEYWORD]
    assert [p.name for p in named] == ["vehicle", "road", "v_x", "plant", "options"]
    # no default but None in the signature: every option's default is FollowOptions'
    assert all(p.default in (p.empty, None) for p in named)
    assert follow_options() == FollowOptions()


def test_an_option_given_twice_must_agree(car, short_road):
    opts = FollowOptions(law="inverse", dt=0.02)
    # the same value twice is one option; the keyword equal to a default is no exception
    assert follow_options(opts, law="inverse", dt=0.02) is opts
    with pytest.raises(OptionError, match="follow option law = 'static' conflicts with "
                                          "options.law = 'inverse'"):
        follow_road(car, short_road, V2, law="static", options=opts)
    with pytest.raises(OptionError, match="follow option dt = 0.01 conflicts with "
                                          "options.dt = 0.02"):
        follow_road(car, short_road, V2, dt=0.01, options=opts)
    with pytest.raises(OptionError, match="a_y_max = 3.0 conflicts with "
                                          r"options.limits.a_y_max = None"):
        follow_options(opts, a_y_max=3.0)
    with pytest.raises(OptionError, match="a_y_max = 3.0 conflicts with limits.a_y_max = 4.0"):
        follow_options(limits=Limits(a_y_max=4.0), a_y_max=3.0)
    assert follow_options(limits=Limits(a_y_max=4.0), a_y_max=4.0).limits == Limits(4.0)
    with pytest.raises(TypeError, match="options must be a FollowOptions"):
        follow_options({"law": "inverse"})
    with pytest.raises(TypeError):
        follow_road(car, short_road, V2, "inverse")  # law is a keyword


def test_metrics_have_one_type_for_one_plant_and_a_batch(car, worse):
    one = follow_road(car, HALF_SHORT, V2, law="inverse", feedback="lqr", plant=worse)
    batch = follow_road(car, HALF_SHORT, V2, law="inverse", feedback="lqr", plant=[car, worse])
    for res, n in ((one, 1), (batch, 2)):
        for field in ("max_cross_track_error", "rms_cross_track_error", "final_heading_error",
                      "max_delta", "max_delta_rate", "max_a_y"):
            value = getattr(res.metrics, field)
            assert isinstance(value, np.ndarray) and value.shape == (n,), field
    # python-control's squeeze: a value for one plant by default, arrays for a batch
    assert np.ndim(one.max_cross_track_error) == 0
    assert one.max_cross_track_error == one.metrics.max_cross_track_error[0]
    assert batch.max_cross_track_error.shape == (2,)
    kept = follow_road(car, HALF_SHORT, V2, law="inverse", feedback="lqr", plant=worse,
                       squeeze=False)
    np.testing.assert_array_equal(kept.max_cross_track_error, one.metrics.max_cross_track_error)
    single = follow_road(car, HALF_SHORT, V2, law="inverse", feedback="lqr", plant=[worse],
                         squeeze=True)
    assert single.max_cross_track_error == one.max_cross_track_error
    assert one.cross_track_error.shape == one.time.shape
    assert batch.cross_track_error.shape == (2, batch.time.size)


def test_road_plots_run_headless(car, road2, road2_laws):
    # every plotted line against an independent computation of what it shows
    import matplotlib
    from scipy.special import fresnel

    matplotlib.use("Agg")
    from lazyveh_ctrl.plotting import roads as rp

    clothoid = rp.plot_clothoid(a=200.0, t_range=(-5.0, 5.0), n=101)
    line = clothoid.artists["clothoid"][0]
    s_int, c_int = fresnel(np.linspace(-5.0, 5.0, 101))  # eqs. (1.80)-(1.81)
    np.testing.assert_allclose(line.get_xdata(), 200.0 * c_int, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(line.get_ydata(), 200.0 * s_int, rtol=1e-9, atol=1e-9)

    r1 = roads.chapter_road_1()
    res = follow_road(car, r1, 20.0, check=False)
    states = res.response.states
    v_y, r, x, y, psi = (np.asarray(states[k]) for k in ("v_y", "r", "X", "Y", "psi"))
    follow = rp.plot_road_following(res)
    path = follow.artists["path"][0]
    np.testing.assert_array_equal(path.get_xdata(), x)
    np.testing.assert_array_equal(path.get_ydata(), y)
    # road centres of curvature, eq. (1.99), from the road's pose at s = v_x t
    ref = r1.evaluate(20.0 * res.time)
    curved = ref.kappa != 0
    centers = follow.artists["centers"][0]
    np.testing.assert_allclose(np.asarray(centers.get_xdata())[curved],
                               (ref.x - np.sin(ref.heading) / ref.kappa)[curved], rtol=1e-12)
    np.testing.assert_allclose(np.asarray(centers.get_ydata())[curved],
                               (ref.y + np.cos(ref.heading) / ref.kappa)[curved], rtol=1e-12)
    icr = follow.artists["icr"][0]
    drawn = np.isfinite(np.asarray(icr.get_xdata(), dtype=float))
    assert drawn.sum() > 0.5 * drawn.size
    x_0, y_0 = _global_icr(20.0, v_y, r, x, y, psi)
    np.testing.assert_allclose(np.asarray(icr.get_xdata(), dtype=float)[drawn], x_0[drawn],
                               rtol=1e-9)
    np.testing.assert_allclose(np.asarray(icr.get_ydata(), dtype=float)[drawn], y_0[drawn],
                               rtol=1e-9)

    # Fig. 1.26 at the middle of the arc: the side slip beta = v_y / v_x there (1.19)
    detail = rp.plot_sideslip_detail(res)
    on_arc = np.flatnonzero(np.abs(ref.kappa) >= 0.999 * np.max(np.abs(ref.kappa)))
    j = on_arc[on_arc.size // 2]
    assert f"side slip {np.degrees(v_y[j] / 20.0):.2f} deg" in detail.ax.get_title()
    # the tangent arrow points along the road at the car's projected point
    tip = np.subtract(detail.artists["tangent"][0].xy, (x[j], y[j]))
    theta = r1.heading(r1.project(x[j], y[j], s_guess=20.0 * res.time[j]).s)
    np.testing.assert_allclose(tip / np.hypot(*tip), [np.cos(theta), np.sin(theta)], atol=1e-9)

    runs = [follow_road(car, r1, v, check=False) for v in (10.0, 15.0)] + [res]
    speed = rp.plot_speed_effect(runs)
    for line, run in zip(speed.artists["beta"], runs, strict=True):
        vy_run = np.asarray(run.response.states["v_y"])
        np.testing.assert_allclose(line.get_ydata(), np.degrees(vy_run / run.v_x), rtol=1e-12)
        np.testing.assert_allclose(line.get_xdata(), run.v_x * run.time, rtol=1e-12)

    laws = [road2_laws[law] for law in ("static", "preview", "inverse")]
    errors = rp.plot_cross_track_error(laws)
    for line, run in zip(errors.artists["errors"], laws, strict=True):
        st = run.response.states
        proj = road2.project(np.asarray(st["X"]), np.asarray(st["Y"]), s_guess=V2 * run.time)
        np.testing.assert_allclose(line.get_ydata(), proj.lateral_offset, atol=1e-9)
        np.testing.assert_allclose(line.get_xdata(), proj.s, atol=1e-9)
        assert f"max {np.max(np.abs(proj.lateral_offset)):.3g} m" in line.get_label()


def test_newton_projection_matches_sampled_window(road2):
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


def test_a_plant_runs_the_same_alone_and_in_a_batch(car, worse):
    # one plant runs the kernel on Python floats, a batch on numpy arrays: the same
    # operations, so the same trajectory to the last bit
    batch = follow_road(car, HALF_SHORT, V2, law="inverse", feedback="lqr",
                        plant=[car] * 9 + [worse])
    one = follow_road(car, HALF_SHORT, V2, law="inverse", feedback="lqr", plant=worse)
    np.testing.assert_array_equal(np.asarray(batch.response.states)[:, -1],
                                  np.asarray(one.response.states))
    np.testing.assert_array_equal(batch.delta[-1], one.delta)
    np.testing.assert_allclose(batch.cross_track_error[-1], one.cross_track_error, rtol=0,
                               atol=1e-12)
    assert one.max_cross_track_error > 1e-4


@pytest.mark.parametrize(("law", "feedback", "s_source"), [
    ("static", None, "time"), ("static", "lqr", "time"), ("static", "lqr", "projection"),
    ("preview", None, "time"), ("preview", "lqr", "time"), ("inverse", None, "time"),
    ("inverse", "lqr", "time")])
def test_no_steer_jump_at_the_end_of_the_road(car, law, feedback, s_source):
    # road 1 ends on an arc: the steer settles there, and its last step is like the one
    # before (it was 2.95 -> 0.58 deg, 236 deg/s, with LQR at 22 m/s)
    res = follow_road(car, roads.chapter_road_1(), 22.0, law=law, feedback=feedback,
                      s_source=s_source, check=False, dt=0.05)
    rate = np.abs(np.diff(res.delta) / np.diff(res.time))
    assert rate[-1] <= 2.0 * rate[-2] + 1e-9
    assert rate[-1] < 1e-6  # rad/s: on the arc the road's curvature does not change
    assert res.max_delta_rate == rate.max() < np.radians(1.0)


@pytest.mark.parametrize(("road", "v_x", "dt"), [
    (roads.chapter_road_1(), 22.0, 0.01), (roads.chapter_road_1(), 13.7, 0.05),
    (roads.chapter_road_2(), 22.0, 0.01), (roads.chapter_road_2(), 9.1, 0.03)])
@pytest.mark.parametrize("shift", [0.0, 0.31])
def test_road_timepts_steps_at_most_dt(road, v_x, dt, shift):
    t = road_timepts(road, v_x, dt, shift)
    assert t[0] == 0.0 and t[-1] == road.length / v_x
    assert np.all(np.diff(t) > 0)
    assert np.max(np.diff(t)) <= dt * (1 + 1e-9)
    # the joins (and the joins a preview time earlier) are on the grid
    for tj in np.concatenate([road.joins / v_x, road.joins / v_x - shift]):
        if 0 < tj < t[-1]:
            assert np.min(np.abs(t - tj)) < 1e-9


def test_road_timepts_along_profiles_steps_at_most_dt(car):
    from lazyveh_ctrl import speed_profile

    road = roads.chapter_road_1()
    for prof, dt in ((speed_profile.limit(car, road, a_y_max=4.0, a_x_min=-3.0, a_x_max=2.0,
                                          v_x_max=30.0), 0.02),
                     (speed_profile.table([0.0, 400.0, 800.0], [12.0, 20.0, 15.0]), 0.05)):
        t = road_timepts(road, prof, dt)
        assert t[0] == 0.0 and t[-1] == float(prof.time(road.length))
        assert np.all(np.diff(t) > 0) and np.max(np.diff(t)) <= dt * (1 + 1e-9)
