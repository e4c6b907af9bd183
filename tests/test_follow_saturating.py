"""Road following on a plant with a saturating tire, and where each law fails."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from lazyveh_ctrl import Tire, Vehicle, follow_road
from lazyveh_ctrl.core.model import GRAVITY
from lazyveh_ctrl.errors import CriticalSpeedError, ManeuverError, OptionError
from lazyveh_ctrl.failure import failure_level
from lazyveh_ctrl.nonlinear import nonlinear_rhs, nonlinear_steady_state
from lazyveh_ctrl.roads import Arc, Clothoid, Line, Road

CAR = Vehicle.from_preset("chapter")
FIALA = dataclasses.replace(CAR, tire=Tire("fiala", mu=0.9))
SHORT = Road([Line(10.0), Clothoid(30.0, 0.0, 0.02), Arc(40.0, 0.02),
              Clothoid(30.0, 0.02, 0.0), Line(15.0)], name="short bend")


def test_saturating_plant_against_solve_ivp():
    """Independent path: nonlinear_rhs in the global frame under the same static steer.

    DOP853 at 1e-12 piece by piece (the steer kinks at the joins). The kernel is within
    7e-10 m of it at dt = 0.01 s (1e-10 m at 0.005 s, 1.2e-8 m at 0.02 s).
    """
    res = follow_road(CAR, SHORT, 15.0, law="static", plant=FIALA, dt=0.01)
    t = res.time
    delta = res.delta
    law = FIALA.tire.law_params()

    def rhs(time, z):
        d = np.interp(time, t, delta)  # the static law is linear in t between samples
        return nonlinear_rhs("fiala", FIALA.params, law, z, 15.0, d)

    cuts = SHORT.joins / 15.0
    edges = np.concatenate([[0.0], cuts, [t[-1]]])
    z, out = res.response.states[:, 0], []
    for t0, t1 in zip(edges[:-1], edges[1:], strict=True):
        # the piece's samples and its end, in one integration
        pts = np.append(t[(t >= t0) & (t < t1)], t1)
        y = solve_ivp(rhs, (t0, t1), z, method="DOP853", rtol=1e-12, atol=1e-12,
                      t_eval=pts).y
        out.append(y[:, :-1])
        z = y[:, -1]
    ref = np.concatenate(out + [z[:, None]], axis=1)
    np.testing.assert_allclose(res.response.states, ref, rtol=0, atol=1e-7)
    # the tire law's a_y, (F_y1 + F_y2)/m, not the linear eq. (1.69)
    a_y = np.array([nonlinear_rhs("fiala", FIALA.params, law, ref[:, i], 15.0, delta[i])[0]
                    + ref[1, i] * 15.0 for i in range(t.size)])
    np.testing.assert_allclose(res.response.outputs["a_y"], a_y, rtol=0, atol=1e-6)


def test_a_grippy_tire_is_the_linear_plant_at_small_slip():
    # a_y 0.6 m/s^2 against mu g = 29 m/s^2: the Fiala deficit ~ C alpha/(3 mu F_z) < 0.5 %
    grippy = dataclasses.replace(CAR, tire=Tire("fiala", mu=3.0))
    # at dt = 0.05 s: the gap is the tire's, not the grid's (9.44e-5 m at 0.01, 0.02 and
    # 0.05 s)
    lin = follow_road(CAR, SHORT, 5.5, law="inverse", feedback="lqr", dt=0.05)
    sat = follow_road(CAR, SHORT, 5.5, law="inverse", feedback="lqr", plant=grippy, dt=0.05)
    gap = np.max(np.abs(sat.cross_track_error - lin.cross_track_error))
    assert 0 < gap <= 1e-3


def test_saturating_plant_needs_the_fast_engine():
    with pytest.raises(OptionError, match="engine with a saturating-tire plant"):
        follow_road(CAR, SHORT, 15.0, law="inverse", feedback="lqr", plant=FIALA,
                    engine="control")


def test_failure_level_of_the_lqr_is_near_the_friction_limit():
    low_mu = dataclasses.replace(CAR, tire=Tire("fiala", mu=0.4))
    kappa = 0.02
    # from 12 m/s (the car is on the road there; 8 m/s took a fifth of the runs' time),
    # at dt = 0.05 s: the same levels tried and found as at the default 0.02 s (errors
    # within 1e-4 m of those)
    res = failure_level(CAR, SHORT, [12.0, 16.0, 20.0], plant=low_mu, law="inverse",
                        feedback="lqr", tolerance=0.25, dt=0.05)
    assert res.failed_at is not None and res.on_road_up_to < res.failed_at
    assert res.failed_at - res.on_road_up_to <= 0.25
    # the car leaves where the arc asks about the tires' limit, mu g
    assert 0.7 <= res.failed_at**2 * kappa / (0.4 * GRAVITY) <= 1.3
    # the linear check's prediction is its 0.5 g speed on the arc
    assert res.predicted == pytest.approx(np.sqrt(0.5 * GRAVITY / kappa), abs=0.25)
    on = res.levels <= res.on_road_up_to
    assert np.all(res.max_cross_track_error[on] <= res.lane_half_width)
    assert np.all(res.max_cross_track_error[~on] > res.lane_half_width)


def test_failure_level_inputs():
    with pytest.raises(ManeuverError, match="increasing"):
        failure_level(CAR, SHORT, [10.0, 8.0])
    with pytest.raises(OptionError, match="kind"):
        failure_level(CAR, SHORT, [10.0], kind="mu")
    with pytest.raises(CriticalSpeedError,
                       match="levels must be below the critical speed 27.3861"):
        failure_level(Vehicle.from_preset("oversteer-demo"), SHORT, [10.0, 30.0])


def test_sweeps_and_simulate_keep_the_tire():
    from lazyveh_ctrl import Maneuver, maneuvers, simulate, sweep

    spread = {"cornering_stiffness_rear": 0.1}
    res = sweep("follow", FIALA, spread=spread, n=2, seed=3, road=SHORT, v_x=15.0,
                law="inverse", feedback="lqr", dt=0.05)
    for rec in res.records:
        plant = FIALA.replace(**{f: rec[f] for f in spread})  # the Fiala tire kept
        one = follow_road(FIALA, SHORT, 15.0, law="inverse", feedback="lqr", plant=plant,
                          dt=0.05)
        assert rec["max_cross_track_error"] == pytest.approx(one.max_cross_track_error,
                                                             rel=1e-12)
    m = maneuvers.chapter_steer_ramp(CAR)
    # simulate runs the saturating car on its own plant (tests/test_simulation.py): on a
    # one-second steer step here, for its title
    step = Maneuver.from_breakpoints(v_x=[(0.0, 20.0)], delta=[(0.0, 0.0), (1.0, 0.01)])
    assert simulate(FIALA, step).title == "simulate (dop853, fiala tire)"
    with pytest.raises(OptionError, match="runs the linear model"):
        sweep("simulate", FIALA, spread=spread, n=2, seed=3, maneuver=m)


def test_saturating_plants_run_the_same_alone_and_in_a_batch():
    # a road that starts on an arc: each plant starts in its own nonlinear steady turn
    road = Road([Arc(40.0, 0.02), Clothoid(30.0, 0.02, 0.0), Line(20.0)], name="arc first")
    plants = [FIALA.replace(mass=m) for m in (900.0, 1100.0)] + [CAR]
    batch = follow_road(CAR, road, 12.0, law="inverse", feedback="lqr", plant=plants, dt=0.05)
    for i, plant in enumerate(plants):
        alone = follow_road(CAR, road, 12.0, law="inverse", feedback="lqr", plant=plant,
                            dt=0.05)
        # the kernel's states to the last bit (the projection's Newton steps on the road
        # run to the batch's largest residual, so the measured error only to round-off)
        np.testing.assert_array_equal(np.asarray(batch.response.states)[:, i],
                                      alone.response.states)
        np.testing.assert_allclose(batch.cross_track_error[i], alone.cross_track_error,
                                   rtol=0, atol=1e-12)
    # each saturating plant starts in its own steady turn of the arc, r = v_x kappa, with
    # the side slip its tires need
    r0 = np.asarray(batch.response.outputs["r"])[:, 0]
    np.testing.assert_allclose(r0, 12.0 * 0.02, rtol=1e-12)
    v_y0 = np.asarray(batch.response.outputs["v_y"])[:, 0]
    for i, plant in enumerate(plants[:2]):
        # an equilibrium of the tire law: both derivatives vanish under the turn's own steer
        delta = nonlinear_steady_state(plant, 12.0, a_y=12.0**2 * 0.02).delta
        x = (v_y0[i], r0[i], 0.0, 0.0, 0.0)
        d = nonlinear_rhs("fiala", plant.params, plant.tire.law_params(), x, 12.0, delta)
        np.testing.assert_allclose(d[:2], 0.0, atol=1e-9)
    assert not np.isclose(v_y0[1], v_y0[2], rtol=1e-3)  # not the linear model's state


# -- issue 19: saturating plants in the kernel's metrics-only mode -------------------------

@pytest.mark.parametrize("case", ["closed loop", "open loop", "speed profile"])
def test_sweep_of_saturating_plants_runs_the_kernels_metrics_only_mode(case):
    """sweep('follow') of a saturating car on the kernel's metrics-only mode
    (closed_loop_metrics with the tire law, backend 'auto' and 'kernel') against the
    time series of run_follow (backend 'follow_road': run_saturating, then measure):
    the same trajectories, the metrics to round-off, a_y the tire law's."""
    from lazyveh_ctrl import speed_profile, sweep
    from lazyveh_ctrl.errors import SweepDefinitionError

    car = FIALA
    kw = {"law": "inverse", "feedback": "lqr"}
    v_x = 15.0
    if case == "open loop":
        kw = {"law": "static", "backend": "kernel"}
    elif case == "speed profile":  # the loads move with a_x (a CG height)
        car = CAR.replace(tire=Tire("pacejka", mu=0.9, cg_height=0.55, C_front=1.35,
                                    E_front=-0.5, C_rear=1.4, E_rear=0.2))
        v_x = speed_profile.table([0.0, 50.0, SHORT.length + 1.0], [13.0, 16.0, 15.0])
    spread = {"cornering_stiffness_rear": 0.2, "mass": 0.1}
    fast = sweep("follow", car, spread=spread, n=2, seed=7, road=SHORT, v_x=v_x, dt=0.05, **kw)
    kw.pop("backend", None)
    full = sweep("follow", car, spread=spread, n=2, seed=7, road=SHORT, v_x=v_x, dt=0.05,
                 backend="follow_road", **kw)
    for a, b in zip(fast.records, full.records, strict=True):
        for k in fast.metrics:
            assert a[k] == pytest.approx(b[k], rel=1e-11, abs=1e-15), k
    assert fast.column("max_a_y").max() > 3.0  # where the tires are well off linear
    with pytest.raises(SweepDefinitionError, match="backend='kernel' runs the fast engine"):
        sweep("follow", car, spread=spread, n=1, seed=7, road=SHORT, v_x=15.0, dt=0.05,
              engine="control", backend="kernel", **kw)
