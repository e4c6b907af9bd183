"""The constrained MPC of lazyveh_ctrl.mpc (issue 23): LQR limit, a dense QP peer, limits."""

import json

import control as ct
import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, follow_road, roads, sweep
from lazyveh_ctrl.actuator import Actuator
from lazyveh_ctrl.cli import main
from lazyveh_ctrl.errors import LazyVehError, OptionError, SweepDefinitionError
from lazyveh_ctrl.mpc import MPCController, MPCOptions, prediction_model

CAR = Vehicle.from_preset("chapter")
#: The first half of the lane-change preset (tests/test_actuator.py): 25 m, 1.7 s at 15 m/s.
HALF_LANE_CHANGE = roads.Road([roads.Line(5.0), roads.Clothoid(10.0, 0.0, 0.02),
                               roads.Clothoid(10.0, 0.02, 0.0)], name="half a lane change")


def _controller(act, n, eps=1e-10, **bounds):
    opts = MPCOptions(horizon=n, dt=0.05, lane_half_width=100.0, eps=eps, max_iter=100000)
    model = prediction_model(CAR, 20.0, opts, act)
    b = {"delta_max": np.inf, "delta_rate_max": np.inf, "a_y_max": np.inf} | bounds
    return model, MPCController(model, opts, b["delta_max"], b["delta_rate_max"], b["a_y_max"])


@pytest.mark.parametrize("act", [None, Actuator(T_d=0.1, tau_s=0.1)])
def test_unconstrained_first_move_is_the_discrete_lqr(act):
    model, ctrl = _controller(act, 20)
    # the LQR's weights (Bryson's rule, steering.BRYSON) on the model, the gain by
    # python-control's DARE: the horizon's terminal cost makes the first move stationary
    k, _, _ = ct.dlqr(model.A, model.B, model.Q, model.r_w)
    rng = np.random.default_rng(23)
    x0 = rng.normal(size=model.A.shape[0]) * 0.01
    zeros = np.zeros(21)
    w0, info = ctrl.step(x0, zeros, zeros, zeros)
    assert info.status is None
    assert w0 == pytest.approx(float(-(k @ x0)[0]), abs=1e-6)


def test_osqp_solution_is_the_dense_solvers_on_a_qp_with_a_binding_rate():
    model, ctrl = _controller(Actuator(tau_s=0.1), 8, delta_rate_max=0.05, a_y_max=3.0)
    x0 = np.zeros(model.A.shape[0])
    x0[0], x0[2] = 0.3, -0.02
    refs = np.zeros(9)
    w0, info = ctrl.step(x0, refs, refs, refs)
    assert info.status is None and abs(w0) == pytest.approx(0.05, abs=1e-8)  # the rate binds
    # the same QP by a dense KKT solve on the rows OSQP found active (its duals y != 0);
    # the dense solution is the QP's optimum if it is feasible and its multipliers have
    # the right signs (a convex QP: KKT conditions suffice), checked below
    p = ctrl.solver_p.toarray()
    p = p + np.triu(p, 1).T
    a, lo, hi, q = ctrl.A.toarray(), ctrl.l, ctrl.u, ctrl.q
    y = ctrl.duals
    act = (lo == hi) | (np.abs(y) > 1e-7)
    b = np.where(y[act] > 0, hi[act], lo[act])
    b = np.where(lo[act] == hi[act], lo[act], b)
    na, nz = int(act.sum()), p.shape[0]
    kkt = np.block([[p, a[act].T], [a[act], np.zeros((na, na))]])
    sol = np.linalg.lstsq(kkt, np.concatenate([-q, b]), rcond=None)[0]
    z, lam = sol[:nz], sol[nz:]
    assert np.all(a @ z >= lo - 1e-7) and np.all(a @ z <= hi + 1e-7)  # primal feasible
    upper = (y[act] > 0) & (lo[act] != hi[act])
    lower = (y[act] < 0) & (lo[act] != hi[act])
    assert np.all(lam[upper] >= -1e-7) and np.all(lam[lower] <= 1e-7)  # dual feasible
    np.testing.assert_allclose(p @ z + q + a[act].T @ lam, 0.0, atol=1e-6)  # stationary
    assert ctrl.plan[ctrl.i_w] == pytest.approx(z[ctrl.i_w], abs=1e-6)
    np.testing.assert_allclose(ctrl.plan, z, atol=1e-6)


def test_the_completion_of_an_unconverged_osqp_iterate_is_the_qps_solution():
    # the binding-rate QP above, OSQP stopped after 25 iterations: its iterate is not the
    # solution; the active-set completion from it equals OSQP run to 1e-10 (whose
    # solution the dense KKT solve above certifies)
    model, exact = _controller(Actuator(tau_s=0.1), 8, delta_rate_max=0.05, a_y_max=3.0)
    opts = MPCOptions(horizon=8, dt=0.05, lane_half_width=100.0, eps=1e-10, max_iter=25)
    short = MPCController(model, opts, np.inf, 0.05, 3.0)
    x0 = np.zeros(model.A.shape[0])
    x0[0], x0[2] = 0.3, -0.02
    refs = np.zeros(9)
    _, info = exact.step(x0, refs, refs, refs)
    assert info.status is None and not info.completed
    short.step(0.5 * x0, refs, refs, refs)  # a plan to warm-start from (a cold start's
    # first iterate goes on with OSQP instead: test_a_cold_start_..._goes_on_with_osqp)
    _, info = short.step(x0, refs, refs, refs)
    assert info.iterations == 25 and info.completed and info.status is None
    np.testing.assert_allclose(short.plan, exact.plan, rtol=0, atol=1e-8)
    np.testing.assert_allclose(short.duals, exact.duals, rtol=1e-6, atol=1e-6)
    # the same with an offset-free disturbance estimate (its own linear cost and equalities)
    d = np.array([1e-3, -2e-3, 5e-4, 1e-3])
    _, info = exact.step(x0, refs, refs, refs, d)
    assert info.status is None and not info.completed
    _, info = short.step(x0, refs, refs, refs, d)
    assert info.completed and info.status is None
    np.testing.assert_allclose(short.plan, exact.plan, rtol=0, atol=1e-8)
    # an iterate that is far off: no certificate, so None (the caller falls back)
    assert short.complete(np.zeros_like(short.plan) + 1e3, np.zeros_like(short.duals),
                          max_changes=1) is None


def test_a_binding_rate_limit_holds_in_the_simulated_steer_and_the_car_stays_close():
    rate = np.deg2rad(5.0)
    res = follow_road(CAR, HALF_LANE_CHANGE, 15.0, law="inverse", feedback="mpc",
                      delta_rate_max=rate, check=False, mpc=MPCOptions(horizon=20, dt=0.05))
    d = res.delta
    steps = np.abs(np.diff(d)) / np.diff(res.time)
    assert steps.max() <= rate * (1 + 1e-12) and steps.max() >= 0.999 * rate  # it binds
    rep = res.mpc
    # the run's grid (dt 0.01 s) has five samples per MPC step (0.05 s)
    assert rep.solve_times.size == (res.time.size - 1) / 5 and rep.iterations.min() >= 1
    assert rep.median <= rep.p99 <= rep.max
    assert rep.cpu_times.size == rep.solve_times.size
    # OSQP stops at max_iter on 11 of the 33 steps (a rate bound active nearly all along
    # the horizon); the active-set completion finishes each of them, so none falls back
    assert len(rep.completed) >= 5 and not rep.fallbacks
    # the same road through the same limited actuator with inverse + LQR
    lqr = follow_road(CAR, HALF_LANE_CHANGE, 15.0, law="inverse", feedback="lqr",
                      delta_rate_max=rate, check=False)
    assert lqr.actuator_limits == "enforced"
    assert res.max_cross_track_error < 0.5 * lqr.max_cross_track_error


def test_mpc_on_a_worn_plant_is_offset_free_and_not_worse_than_inverse_plus_lqr():
    # 2.25 s of arc after the clothoid: long enough for the standing error to show
    road = roads.Road([roads.Line(10.0), roads.Clothoid(30.0, 0.0, 0.01),
                       roads.Arc(45.0, 0.01)], name="short")
    worn = CAR.replace(cornering_stiffness_front=1.2 * CAR.cornering_stiffness_front,
                       cornering_stiffness_rear=0.8 * CAR.cornering_stiffness_rear)
    lqr = follow_road(CAR, road, 20.0, law="inverse", feedback="lqr", plant=worn)
    res = follow_road(CAR, road, 20.0, law="inverse", feedback="mpc", plant=worn,
                      mpc=MPCOptions(horizon=10, dt=0.05), dt=0.05)
    # the goal where nothing binds: at most 1.2 x inverse + LQR + 1 mm (measured
    # 1.36 mm against 6.51 mm)
    assert res.max_cross_track_error <= 1.2 * lqr.max_cross_track_error + 1e-3
    assert not res.mpc.fallbacks and not res.mpc.slack
    # offset-free: in the arc the estimated model error takes the cross-track error to 0
    # (measured 7e-6 m at the end), where the proportional LQR keeps 6.1 mm
    e = res.response.outputs["cross_track_error"]
    assert abs(e[-1]) < 2e-5 and lqr.response.outputs["cross_track_error"][-1] > 5e-3
    # without the estimate the MPC trusts its model: the standing error of a proportional
    # law, larger than the LQR's (its discrete gain on e_y is 0.31 against the LQR's 0.5):
    # measured 16.4 mm at the end
    trusting = follow_road(CAR, road, 20.0, law="inverse", feedback="mpc", plant=worn,
                           mpc=MPCOptions(horizon=10, dt=0.05, disturbance_time=None),
                           dt=0.05)
    assert trusting.response.outputs["cross_track_error"][-1] > 2 * lqr.max_cross_track_error


@pytest.mark.parametrize(("kwargs", "text"), [
    ({"horizon": 0}, "horizon must be an integer 1 to 500 MPC steps, got 0"),
    ({"horizon": 501}, "got 501"),
    ({"horizon": 2.5}, "got 2.5"),
    ({"dt": -0.1}, "mpc dt must be finite and > 0 s, got -0.1"),
    ({"weights": {"e_y": -1.0}}, r"weights\['e_y'\] \(a Bryson bound\) must be finite "
                                 "and > 0 m, got -1.0"),
    ({"weights": {"speed": 1.0}}, "weights key must be one of"),
    ({"disturbance_time": 0.0}, "mpc disturbance_time must be finite and > 0 s, got 0.0"),
])
def test_bad_mpc_options_are_one_line_errors(kwargs, text):
    with pytest.raises(OptionError, match=text) as err:
        MPCOptions(**kwargs)
    assert isinstance(err.value, LazyVehError) and "\n" not in str(err.value)


def test_a_delay_that_is_not_a_whole_number_of_steps_is_refused():
    with pytest.raises(OptionError, match="mpc dt = 0.03 s must divide the actuator's delay"):
        prediction_model(CAR, 20.0, MPCOptions(dt=0.03), Actuator(T_d=0.1))


def test_an_mpc_step_that_is_not_a_whole_number_of_the_runs_steps_is_refused():
    with pytest.raises(OptionError, match="mpc dt = 0.025 s must be a whole number of the "
                                          "run's steps dt = 0.01 s"):
        follow_road(CAR, HALF_LANE_CHANGE, 15.0, feedback="mpc", mpc=MPCOptions(dt=0.025))


def test_the_run_between_the_mpc_steps_is_the_plant_on_the_runs_grid():
    # dt = 0.01 s samples the plant between the MPC's 0.05 s steps: the same run (the
    # RK4 steps are the same), its MPC-step samples those of the run at dt = 0.05 to
    # rounding (measured 1e-16), and the command a ramp between them
    kw = {"law": "inverse", "feedback": "mpc", "mpc": MPCOptions(horizon=10, dt=0.05),
          "delta_rate_max": np.deg2rad(5.0), "check": False}
    fine = follow_road(CAR, HALF_LANE_CHANGE, 15.0, dt=0.01, **kw)
    coarse = follow_road(CAR, HALF_LANE_CHANGE, 15.0, dt=0.05, **kw)
    assert fine.time.size == 5 * (coarse.time.size - 1) + 1
    for name in ("cross_track_error", "v_y", "r", "X", "Y"):
        np.testing.assert_allclose(fine.response.outputs[name][::5],
                                   coarse.response.outputs[name], rtol=0, atol=1e-12)
    cmd = fine.delta_cmd if fine.delta_cmd is not None else fine.delta
    np.testing.assert_allclose(cmd[2::5], 0.6 * cmd[0:-5:5] + 0.4 * cmd[5::5], atol=1e-15)
    assert fine.max_cross_track_error >= coarse.max_cross_track_error


def test_follow_refuses_what_the_mpc_does_not_run():
    road = HALF_LANE_CHANGE
    with pytest.raises(OptionError, match="engine with feedback 'mpc' must be one of 'fast'"):
        follow_road(CAR, road, 15.0, feedback="mpc", engine="control")
    with pytest.raises(OptionError, match="feedback with mpc options must be one of 'mpc'"):
        follow_road(CAR, road, 15.0, feedback="lqr", mpc=MPCOptions())
    with pytest.raises(OptionError, match="plant must be one Vehicle with a linear tire"):
        follow_road(CAR, road, 15.0, feedback="mpc", plant=[CAR, CAR])
    with pytest.raises(TypeError, match="mpc must be an MPCOptions or None, got dict"):
        follow_road(CAR, road, 15.0, feedback="mpc", mpc={"horizon": 5})
    banked = roads.Road(road.segments, name="banked", bank=roads.Bank.constant(0.05))
    with pytest.raises(OptionError, match=r"follow_road\(feedback='mpc'\) does not take "
                                          "road roll: road 'banked' is banked"):
        follow_road(CAR, banked, 15.0, feedback="mpc")


def test_follow_cli_runs_the_mpc_and_reports_its_solves(capsys):
    argv = ["follow", "--road", "lane-change", "--vx", "15", "--law", "inverse", "--dt", "0.1",
            "--feedback", "mpc", "--horizon", "10", "--mpc-dt", "0.1"]
    assert main(argv + ["--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    rep = data["mpc"]
    # 130 m at 15 m/s on a 0.1 s grid: 87 samples (the last whole step at 8.6 s), a solve
    # before each step
    assert rep["steps"] == 86 and data["feedback"] == "mpc" and data["duration"] == 8.6
    assert rep["solve_time"]["median"] <= rep["solve_time"]["max"]
    assert data["max_cross_track_error"] < 0.01 and not rep["fallbacks"]  # measured 0.0029 m
    for flags, text in ((["--horizon", "0"], "--horizon must be an integer 1 to 500"),
                        (["--mpc-dt", "-1"], "--mpc-dt must be finite and > 0 s, got -1.0")):
        assert main(argv[:-4] + flags) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"lazyveh-ctrl: error: {text}") and "\n" not in err
    assert main(argv[:7] + ["--feedback", "lqr", "--horizon", "20"]) == 2
    assert capsys.readouterr().err.strip() == (
        "lazyveh-ctrl: error: --horizon needs --feedback mpc, got --feedback lqr")


def test_sweep_follow_with_the_mpc_runs_each_car_as_follow_road_does():
    road = roads.Road([roads.Line(10.0), roads.Clothoid(20.0, 0.0, 0.01)], name="short")
    opts = MPCOptions(horizon=10, dt=0.05)
    kw = {"road": road, "v_x": 20.0, "law": "inverse", "feedback": "mpc", "mpc": opts,
          "dt": 0.05}
    res = sweep("follow", CAR, spread={"cornering_stiffness_rear": 0.2}, n=2, seed=1, **kw)
    for rec in res.records:
        plant = CAR.replace(cornering_stiffness_rear=rec["cornering_stiffness_rear"])
        one = follow_road(CAR, road, 20.0, law="inverse", feedback="mpc", mpc=opts,
                          plant=plant, dt=0.05)
        assert rec["max_cross_track_error"] == one.max_cross_track_error
        assert rec["max_delta_rate"] == one.max_delta_rate and rec["max_a_y"] == one.max_a_y
    assert len({rec["max_cross_track_error"] for rec in res.records}) == 2
    with pytest.raises(SweepDefinitionError, match="backend='kernel' cannot host the MPC"):
        sweep("follow", CAR, spread={"cornering_stiffness_rear": 0.2}, n=2, seed=1,
              backend="kernel", **kw)


def test_the_mpc_as_a_python_control_system_in_a_loop_is_the_discrete_lqr_unconstrained():
    model, ctrl = _controller(Actuator(T_d=0.1, tau_s=0.1), 20, eps=1e-8)
    mpc = ctrl.iosystem()
    nx = model.A.shape[0]
    plant = ct.ss(model.A, model.B, np.eye(nx), 0, 0.05, inputs="w", outputs=model.states,
                  states=model.states, name="errors")
    loop = ct.interconnect([plant, mpc], inputs=[], outputs=model.states + ["w"])
    rng = np.random.default_rng(7)
    x0 = rng.normal(size=nx) * 0.01
    t = np.arange(15) * 0.05
    res = ct.input_output_response(loop, t, 0, np.concatenate([x0, np.zeros(20)]))
    # the independent path: the closed loop of python-control's discrete LQR gain
    k, _, _ = ct.dlqr(model.A, model.B, model.Q, model.r_w)
    x, expect = x0, []
    for _ in t:
        expect.append(np.append(x, -(k @ x)[0]))
        x = (model.A - model.B @ k) @ x
    np.testing.assert_allclose(res.outputs.T, np.array(expect), rtol=0, atol=1e-6)
    assert np.abs(res.outputs[0]).max() > 1e-3  # it moves


def test_the_mpc_system_holds_its_rate_bound_in_an_interconnected_loop():
    model, ctrl = _controller(None, 20, eps=1e-8, delta_rate_max=0.05)
    loop = ct.interconnect([ct.ss(model.A, model.B, np.eye(5), 0, 0.05, inputs="w",
                                  outputs=model.states, states=model.states),
                            ctrl.iosystem()], inputs=[], outputs=model.states + ["w"])
    x0 = np.zeros(25)
    x0[0] = 0.3
    res = ct.input_output_response(loop, np.arange(12) * 0.05, 0, x0)
    w = res.outputs[-1]
    assert np.abs(w).max() <= 0.05 + 1e-9 and np.sum(np.abs(w) > 0.05 - 1e-7) >= 3


def test_the_mpc_along_a_speed_profile():
    from lazyveh_ctrl import speed_profile

    road = roads.Road([roads.Line(5.0), roads.Clothoid(15.0, 0.0, 0.01),
                       roads.Arc(10.0, 0.01)], name="short")
    worn = CAR.replace(cornering_stiffness_front=1.2 * CAR.cornering_stiffness_front,
                       cornering_stiffness_rear=0.8 * CAR.cornering_stiffness_rear)
    opts = MPCOptions(horizon=10, dt=0.05)
    kw = {"law": "inverse", "feedback": "mpc", "mpc": opts, "plant": worn, "dt": 0.05}
    # a constant profile is the constant speed: the LTV path (models scheduled each step,
    # the profile's feed-forward by the LPV response) against the LTI one (measured 1.4e-8)
    const = follow_road(CAR, road, speed_profile.constant(20.0), **kw)
    fixed = follow_road(CAR, road, 20.0, **kw)
    np.testing.assert_allclose(const.response.outputs["cross_track_error"],
                               fixed.response.outputs["cross_track_error"], rtol=0, atol=1e-7)
    # a speed ramp, the worn plant: not worse than inverse + LQR along the same profile
    # (measured 2.16 mm against 5.45 mm), and the stages follow the speed
    ramp = speed_profile.table([0.0, road.length], [15.0, 22.0])
    res = follow_road(CAR, road, ramp, **kw)
    lqr = follow_road(CAR, road, ramp, law="inverse", feedback="lqr", plant=worn)
    assert res.max_cross_track_error <= 1.2 * lqr.max_cross_track_error + 1e-3
    assert not res.mpc.fallbacks and not res.mpc.slack
    v = res.response.outputs["v_x"]
    assert v[0] == 15.0 and v[-1] > 21.5


def test_a_cold_start_the_completion_cannot_finish_goes_on_with_osqp():
    # from a 0.3 m offset with the rate bound active nearly all along the horizon, OSQP
    # stops at max_iter and the active set does not settle from that rough iterate; OSQP
    # goes on from it (measured: solved after 550 iterations), so no fallback
    opts = MPCOptions(horizon=20, dt=0.05, lane_half_width=100.0)
    model = prediction_model(CAR, 20.0, opts)
    ctrl = MPCController(model, opts, np.inf, 0.05, np.inf)
    x0 = np.zeros(model.A.shape[0])
    x0[0], x0[2] = 0.3, -0.02
    refs = np.zeros(21)
    w0, info = ctrl.step(x0, refs, refs, refs)
    assert info.status is None and info.iterations > opts.max_iter
    assert w0 == pytest.approx(-0.05, abs=1e-4)
