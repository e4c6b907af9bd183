"""Road following along a speed profile: the LPV laws, the kernel and the outputs."""

import numpy as np
import pytest
from reference import global_frame_rhs
from scipy.integrate import solve_ivp

from lazyveh_ctrl import Vehicle, follow_road, roads, speed_profile, steering
from lazyveh_ctrl.core.closedloop import lpv_response, stage_times
from lazyveh_ctrl.core.model import speed_coefficients, state_matrices
from lazyveh_ctrl.errors import CriticalSpeedError, SpeedProfileError
from lazyveh_ctrl.feasibility import check_feasibility
from lazyveh_ctrl.plant import steady_state_gains
from lazyveh_ctrl.roads import Arc, Clothoid, Line, Road

CAR = Vehicle.from_preset("chapter")
ROAD_1 = roads.chapter_road_1()
LIMITS = {"a_y_max": 4.0, "a_x_min": -3.0, "a_x_max": 2.0, "v_x_max": 30.0}
# the runs reach a_y_max to the 1 % of the profile's knots, and the transient a little more
CHECK = {"a_y_max": 1.05 * LIMITS["a_y_max"]}


@pytest.fixture(scope="module")
def limit_profile():
    return speed_profile.limit(CAR, ROAD_1, **LIMITS)


@pytest.fixture(scope="module")
def static_run(limit_profile):
    """The static law on road 1 along the limit profile: run once for three tests."""
    return follow_road(CAR, ROAD_1, limit_profile, law="static", **CHECK)


def test_speed_coefficients_give_the_state_matrices():
    params = np.array([CAR.params, 1.3 * CAR.params])
    p00, p01, p10, p11, b0, b1 = speed_coefficients(params)
    for v in (3.0, 17.5, 41.0):
        a, b = state_matrices(params, v)
        rebuilt = np.stack([np.stack([p00 / v, p01 / v - v], -1),
                            np.stack([p10 / v, p11 / v], -1)], -2)
        np.testing.assert_allclose(a, rebuilt, rtol=1e-14)
        np.testing.assert_allclose(b, np.stack([b0, b1], -1), rtol=1e-15)


#: The pieces of roads 1 and 2 (road 1 starts on an arc, road 2 on a clothoid and ends on
#: a line) over 160 and 170 m instead of 800 and 956 m: the runs cost per time step.
SHORT_1 = Road([Arc(60.0, 1.0 / 160.0), Clothoid(40.0, 1.0 / 160.0, 1.0 / 80.0),
                Arc(60.0, 1.0 / 80.0)], name="road 1's pieces")
SHORT_2 = Road([Clothoid(40.0, 0.0, 0.01), Arc(60.0, 0.01), Clothoid(40.0, 0.01, 0.0),
                Line(30.0)], name="road 2's pieces")


@pytest.mark.parametrize("road", [SHORT_1, SHORT_2], ids=["road-1-pieces", "road-2-pieces"])
@pytest.mark.parametrize("law, feedback", [("static", None), ("preview", None),
                                           ("inverse", None), ("static", "lqr"),
                                           ("inverse", "lqr")])
def test_constant_profile_is_the_constant_speed_run(road, law, feedback):
    """The profile path (the LPV kernel, the LPV laws by RK4) against today's constant speed.

    At a constant speed the inverse law and the nominal response are exact (first-order
    hold); along the profile they come from RK4 on the LPV model. Both hold the steer and
    the wanted errors linearly between samples.
    """
    at_speed = follow_road(CAR, road, 18.0, law=law, feedback=feedback)
    along = follow_road(CAR, road, speed_profile.constant(18.0), law=law, feedback=feedback)
    np.testing.assert_array_equal(at_speed.time, along.time)
    for name in ("cross_track_error", "X", "Y", "psi", "delta"):
        np.testing.assert_allclose(along.response.outputs[name], at_speed.response.outputs[name],
                                   rtol=0, atol=1e-9, err_msg=name)
    np.testing.assert_allclose(along.v_x_samples, 18.0, rtol=1e-15)
    np.testing.assert_allclose(along.s_ref, 18.0 * along.time, rtol=1e-12, atol=1e-9)


def test_static_law_against_solve_ivp_on_a_table():
    """Independent path: the plant with ds/dt = v_x(s) in the global frame, by DOP853.

    The steer is the package's convention, sampled and held linearly between samples;
    the samples are checked against the static law at solve_ivp's own s(t). The
    reference runs from sample to sample (the held steer kinks at each one) and across
    the knots and joins (where v_x(s) and the curvature kink): converged, the same to
    1e-11 m at rtol 1e-10 and 1e-12. At dt = 0.1 s and two RK4 substeps the kernel is
    within 9e-8 m of it on road 2 (1.8e-6 m with one substep), 2.6e-7 m on road 2's
    pieces over 170 m, whose clothoids are three times as steep (each solve_ivp from
    sample to sample costs a millisecond or more: road 2 has 500 samples, these 100).
    """
    road = SHORT_2
    prof = speed_profile.table([0.0, 40.0, 110.0, road.length + 1.0],
                               [14.0, 18.0, 16.0, 17.0], name="table")
    res = follow_road(CAR, road, prof, law="static", dt=0.1, substeps=2)
    p = CAR.params
    t, held = res.time, np.asarray(res.delta)

    def rhs(time, z):
        v = float(prof(min(z[5], road.length)))
        return [*global_frame_rhs(*state_matrices(p, v), v, np.interp(time, t, held), z), v]

    cuts = np.union1d(prof.time(prof.s[1:-1]), prof.time(road.joins))
    edges = np.union1d(t, cuts[cuts < t[-1]])
    z = np.append(res.response.states[:, 0], 0.0)
    at_edges = [z]
    for t0, t1 in zip(edges[:-1], edges[1:], strict=True):
        z = solve_ivp(rhs, (t0, t1), z, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
        at_edges.append(z)
    ref = np.transpose(at_edges)[:, np.searchsorted(edges, t)]
    np.testing.assert_allclose(res.response.states[2:4], ref[2:4], rtol=0, atol=1e-6)
    np.testing.assert_allclose(res.s_ref, ref[5], rtol=0, atol=1e-6)
    s_ivp = np.minimum(ref[5], road.length)
    law = road.curvature(s_ivp) / steady_state_gains(CAR, prof(s_ivp), "kappa")
    np.testing.assert_allclose(held, law, rtol=0, atol=1e-9)


def test_lpv_inverse_holds_the_path_curvature():
    t_out = np.linspace(0.0, 4.0, 401)
    tq = stage_times(t_out, 1)
    v = 15.0 + 2.0 * tq
    a_x = np.full(tq.size, 2.0)
    kappa = 0.01 * np.sin(tq)
    v_y, r, delta = lpv_response(CAR.params, tq, v, (0.0, 0.0), path_curvature=kappa, a_x=a_x)
    # the forced response to that steer, integrated independently, has that path curvature
    p00, p01, p10, p11, b0, b1 = speed_coefficients(CAR.params)
    d_of_t = np.interp(tq, t_out, delta)

    def rhs(t, x):
        vt = 15.0 + 2.0 * t
        d = np.interp(t, t_out, delta)
        return [(p00 * x[0] + p01 * x[1]) / vt - vt * x[1] + b0 * d,
                (p10 * x[0] + p11 * x[1]) / vt + b1 * d]

    sol = solve_ivp(rhs, (0.0, 4.0), [0.0, 0.0], t_eval=t_out, rtol=1e-11, atol=1e-12,
                    method="DOP853")
    np.testing.assert_allclose(sol.y[0], v_y, atol=2e-5)
    np.testing.assert_allclose(sol.y[1], r, atol=2e-5)
    vt, at = v[::2], a_x[::2]
    path = ((p00 * v_y + p01 * r - at * v_y) / vt + b0 * d_of_t[::2]) / vt**2
    np.testing.assert_allclose(path, kappa[::2], rtol=0, atol=1e-12)


def test_goals_on_road_1_at_the_limit_profile(limit_profile):
    inverse = follow_road(CAR, ROAD_1, limit_profile, law="inverse", **CHECK)
    assert inverse.max_cross_track_error <= 0.05
    # the run's |a_y| is the profile's limit (the steady state of each curvature)
    assert abs(inverse.max_a_y - 4.0) <= 0.02 * 4.0
    worse = CAR.replace(cornering_stiffness_front=1.2 * CAR.cornering_stiffness_front,
                        cornering_stiffness_rear=0.8 * CAR.cornering_stiffness_rear)
    closed = follow_road(CAR, ROAD_1, limit_profile, law="inverse", feedback="lqr",
                         plant=worse, **CHECK)
    assert closed.max_cross_track_error <= 0.1
    open_loop = follow_road(CAR, ROAD_1, limit_profile, law="inverse", plant=worse, **CHECK)
    assert open_loop.max_cross_track_error > 10 * closed.max_cross_track_error
    # the scheduled gain follows the speed
    k_start = steering.lqr_schedule(CAR).gain(float(limit_profile(0.0)))
    np.testing.assert_allclose(closed.gain, k_start, rtol=1e-12)


def test_profile_run_series_and_json(limit_profile, static_run):
    res = static_run
    t_end = float(limit_profile.time(ROAD_1.length))
    assert res.time[-1] == pytest.approx(t_end, rel=1e-12)
    np.testing.assert_allclose(res.s_ref, limit_profile.arc_length(res.time), rtol=0,
                               atol=1e-9)
    np.testing.assert_allclose(res.v_x_samples, limit_profile(res.s_ref), rtol=1e-12)
    d = res.to_dict()
    assert d["v_x"] is None and d["speed_profile"] == limit_profile.name
    assert d["duration"] == pytest.approx(t_end, rel=1e-12)
    assert d["v_x_samples"]["min"] == pytest.approx(limit_profile.v_x.min(), rel=1e-9)
    assert d["v_x_samples"]["mean"] == pytest.approx(ROAD_1.length / t_end, rel=1e-12)
    assert d["max_longitudinal_acceleration"] == pytest.approx(3.0, rel=1e-6)


def test_engines_agree_along_a_profile():
    # a short road (python-control's interconnect costs seconds per simulated second) and a
    # profile that brakes into the bend and drives out of it (20.5 -> 17.3 -> 19.7 m/s)
    road = Road([Line(5.0), Clothoid(15.0, 0.0, 0.01), Arc(20.0, 0.01),
                 Clothoid(15.0, 0.01, 0.0), Line(7.5)], name="short")
    prof = speed_profile.limit(CAR, road, a_y_max=3.0, a_x_min=-3.0, a_x_max=2.0, v_x_max=25.0)
    worse = CAR.replace(cornering_stiffness_rear=0.8 * CAR.cornering_stiffness_rear)
    fast = follow_road(CAR, road, prof, law="inverse", feedback="lqr", plant=worse, dt=0.02)
    ctrl = follow_road(CAR, road, prof, law="inverse", feedback="lqr", plant=worse, dt=0.02,
                       engine="control",
                       solve_ivp_kwargs={"method": "RK45", "rtol": 1e-6, "atol": 1e-8})
    assert fast.max_cross_track_error > 1e-3  # not trivially zero
    # python-control and scipy hold v_x and delta_ff linearly between samples, the kernel
    # reads them at every stage: the hold differs by O(dt^2) (the small a_x kinks of the
    # limit profile fall between samples), some micrometres on this road
    np.testing.assert_allclose(ctrl.cross_track_error, fast.cross_track_error, atol=2e-5)
    opened = follow_road(CAR, road, prof, law="static", engine="scipy")
    static = follow_road(CAR, road, prof, law="static")
    assert static.max_cross_track_error > 1e-2
    bound = 1e-4 * np.max(np.abs(static.cross_track_error))  # the hold of v_x, relative
    np.testing.assert_allclose(opened.cross_track_error, static.cross_track_error, atol=bound)


def test_feasibility_along_a_profile(limit_profile):
    ok = check_feasibility(CAR, ROAD_1, limit_profile, **CHECK)
    assert ok.feasible and ok.v_x is None
    np.testing.assert_allclose(ok.a_y,
                               limit_profile(ok.s) ** 2 * ok.kappa, rtol=1e-12)
    assert ok.limiting_quantity == "a_y"
    fast = speed_profile.constant(30.0)
    bad = check_feasibility(CAR, ROAD_1, fast, a_y_max=4.0)
    assert not bad.feasible
    seg = bad.limiting_segment
    start = sum(s.length for s in ROAD_1.segments[:seg])
    assert start <= bad.limiting_s <= start + ROAD_1.segments[seg].length
    assert any(f"(segment {seg})" in w for w in bad.warnings)
    # the steer rate along a profile: v_x d(kappa/S_kappa)/ds, against a difference quotient
    i = np.argsort(ok.s)
    s, steer = ok.s[i], ok.delta[i]
    inner = (s > 1.0) & (s < ROAD_1.length - 1.0)
    fd = np.gradient(steer, s) * limit_profile(s)
    mid = inner & (np.abs(np.gradient(np.gradient(steer, s), s)) < 1e-7)
    np.testing.assert_allclose(ok.delta_rate[i][mid], fd[mid], rtol=2e-2, atol=1e-5)


def test_bad_profiles_are_refused(limit_profile):
    short = speed_profile.table([0.0, 100.0], [20.0, 20.0])
    with pytest.raises(SpeedProfileError, match="shorter than the road"):
        follow_road(CAR, ROAD_1, short)
    demo = Vehicle.from_preset("oversteer-demo")
    with pytest.raises(CriticalSpeedError, match="v_x must be below the critical speed"):
        follow_road(demo, ROAD_1, speed_profile.constant(60.0), check=False)


def test_static_law_error_is_the_lazy_drift(static_run):
    """The chapter's mechanism explains the static law's error along the profile.

    The car is lazy: its state is the steady state of the moment plus the
    first-order lag correction :math:`A^{-1}\\dot x_{ss}` (the QSS prediction of
    Sect. 1.3, with the speed now changing too). Each change of curvature or of
    speed leaves a course offset of about :math:`\\Delta\\beta_{ss} - \\tau_r\\Delta
    r_{ss} = \\Delta\\delta(S_\\beta - \\tau S_r)` at a constant speed, and on the arcs the
    path radius is :math:`\\sqrt{1 + \\beta^2}/\\kappa`. Integrating that predicted
    course gives the path the static law drives, without simulating the plant.
    """
    from scipy.integrate import cumulative_trapezoid

    res = static_run
    t, v = res.time, res.v_x_samples
    delta = ROAD_1.curvature(res.s_ref) / steady_state_gains(CAR, v, "kappa")
    gains = steady_state_gains(CAR, v)
    x_ss = np.stack([gains[:, 0] * delta, gains[:, 1] * delta], axis=-1)
    a, _ = state_matrices(CAR.params, v)
    x = x_ss + np.linalg.solve(a, np.gradient(x_ss, t, axis=0)[..., None])[..., 0]
    beta = x[:, 0] / v
    course = res.response.states[4, 0] + cumulative_trapezoid(x[:, 1], t, initial=0.0) \
        + np.arctan(beta)
    speed = v * np.sqrt(1.0 + beta**2)
    px = res.response.states[2, 0] + cumulative_trapezoid(speed * np.cos(course), t, initial=0)
    py = res.response.states[3, 0] + cumulative_trapezoid(speed * np.sin(course), t, initial=0)
    predicted = ROAD_1.project(px, py, s_guess=res.s_ref).lateral_offset
    peak = res.max_cross_track_error
    assert 0.2 < peak < 0.4  # tens of centimetres, against 0.04 m for the inverse law
    assert abs(np.max(np.abs(predicted)) - peak) <= 0.1 * peak
    np.testing.assert_allclose(predicted, res.cross_track_error, rtol=0, atol=0.15 * peak)


@pytest.fixture(scope="module")
def short_profile():
    """The limit profile on road 1's pieces over 160 m: 25.3 m/s on R = 160 m, 17.9 on 80.

    For the batch runs of the kernel, which cost per time step whatever the batch.
    """
    return speed_profile.limit(CAR, SHORT_1, **LIMITS)


def test_monte_carlo_along_a_profile(short_profile):
    from lazyveh_ctrl import sweep

    spread = {"cornering_stiffness_front": 0.2, "cornering_stiffness_rear": 0.2}
    res = sweep("follow", CAR, spread=spread, n=6, seed=7, road=SHORT_1, v_x=short_profile,
                law="inverse", feedback="lqr", dt=0.02, **CHECK)
    for rec in res.records[:3]:
        plant = CAR.replace(**{f: rec[f] for f in spread})
        one = follow_road(CAR, SHORT_1, short_profile, law="inverse", feedback="lqr",
                          plant=plant, dt=0.02, **CHECK)
        # the metrics-only kernel against the full series of one run
        assert rec["max_cross_track_error"] == pytest.approx(one.max_cross_track_error,
                                                             rel=1e-9)
        assert rec["max_a_y"] == pytest.approx(
            one.max_a_y, rel=1e-9)


def test_a_plant_runs_the_same_alone_and_in_a_batch_along_a_profile(short_profile):
    cars = [CAR, CAR.replace(mass=1.1 * CAR.mass),
            CAR.replace(cornering_stiffness_rear=0.9 * CAR.cornering_stiffness_rear)]
    batch = follow_road(CAR, SHORT_1, short_profile, law="inverse", feedback="lqr",
                        plant=cars, dt=0.02, **CHECK)
    for i, car in enumerate(cars):
        alone = follow_road(CAR, SHORT_1, short_profile, law="inverse", feedback="lqr",
                            plant=car, dt=0.02, **CHECK)
        # the same IEEE operations on floats and on arrays: equal to the last bit
        np.testing.assert_array_equal(batch.cross_track_error[i], alone.cross_track_error)
    assert batch.max_cross_track_error[1] != batch.max_cross_track_error[0]


def test_the_static_law_at_the_cars_own_arc_length_along_a_profile(limit_profile,
                                                                    static_run):
    by_time = static_run
    own = follow_road(CAR, ROAD_1, limit_profile, law="static", s_source="projection",
                      **CHECK)
    # reading the road where the car is, not where the reference point is, changes the
    # error by the lazy drift's along-track part only: the same tens of centimetres
    assert 0.5 * by_time.max_cross_track_error <= own.max_cross_track_error \
        <= 1.5 * by_time.max_cross_track_error
    assert not np.array_equal(own.delta, by_time.delta)


# --- the laws that know the actuator, along a speed profile (issue 20 leftovers) ---

def test_the_laws_that_know_the_actuator_run_along_a_speed_profile():
    """Compensation, the LQR designed with the actuator and its integral action along a speed
    profile (they ran at a constant speed only). On a constant-speed profile they are the
    constant-speed runs (whose inverse is the LTI one, exact on a grid that divides T_d): the
    preview law to 1e-5 m; the inverse + LQR with integral action on the worn plant to 5 mm
    (the lag's inverse reads the LPV inverse's rate by differences, which round its kinks).
    On a speed ramp the compensated inverse stays within 5 mm where the one that ignores the
    actuator is 0.9 m off, and a batch runs each car as alone, to the bit."""
    from lazyveh_ctrl.actuator import Actuator

    car = Vehicle.from_preset("chapter")
    worn = car.replace(cornering_stiffness_front=1.2 * car.cornering_stiffness_front,
                       cornering_stiffness_rear=0.8 * car.cornering_stiffness_rear)
    road = Road([Line(5.0), Clothoid(10.0, 0.0, 0.02), Clothoid(10.0, 0.02, 0.0)],
                name="half a lane change")
    lazy = Actuator(T_d=0.2, tau_s=0.1)
    flat = speed_profile.table([0.0, road.length], [15.0, 15.0])
    for kw, tol in (({"law": "preview"}, 1e-5),
                    ({"law": "inverse", "feedback": "lqr", "plant": worn, "integral": True},
                     5e-3)):
        const = follow_road(car, road, 15.0, actuator=lazy, check=False, **kw)
        along = follow_road(car, road, flat, actuator=lazy, check=False, **kw)
        for name in ("X", "Y"):
            assert abs(along.response.outputs[name][-1] - const.response.outputs[name][-1]) < tol
        assert along.max_cross_track_error == pytest.approx(const.max_cross_track_error,
                                                            abs=tol)
    assert np.size(along.gain) == 4 + 2 + 1  # the lag's and the Pade delay's states, the integral
    ramp = speed_profile.table([0.0, road.length], [12.0, 18.0])
    ignores = follow_road(car, road, ramp, law="inverse", actuator=lazy, compensate=False,
                          check=False)
    knows = follow_road(car, road, ramp, law="inverse", actuator=lazy, check=False)
    assert ignores.max_cross_track_error > 0.5  # 0.90 m
    assert knows.max_cross_track_error < 5e-3  # 2.5 mm (the ideal actuator's: 1e-5 m)
    kw = {"law": "inverse", "feedback": "lqr", "actuator": lazy, "integral": True,
          "check": False}
    both = follow_road(car, road, ramp, plant=[car, worn], **kw)
    alone = follow_road(car, road, ramp, plant=worn, **kw)
    assert np.array_equal(both.delta_cmd[1], np.ravel(alone.delta_cmd))
    assert np.array_equal(both.response.outputs["Y"][1], alone.response.outputs["Y"])
