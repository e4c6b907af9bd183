"""The steering actuator (issue 20): delay, lag, limits; python-control system; checks."""

import json
import math

import control as ct
import numpy as np
import pytest
from reference import global_frame_rhs
from scipy.integrate import solve_ivp

from lazyveh_ctrl import Vehicle, follow_road, lateral_plant, roads, steering
from lazyveh_ctrl.actuator import (
    Actuator,
    ActuatorError,
    actuator_system,
    check_delay_within,
    check_pade_order,
    command_response,
    linear_system,
)
from lazyveh_ctrl.cli import main
from lazyveh_ctrl.core.model import state_matrices
from lazyveh_ctrl.errors import LazyVehError, OptionError, VehicleParameterError

KW = {"solve_ivp_method": "DOP853", "solve_ivp_kwargs": {"rtol": 1e-9, "atol": 1e-12}}


@pytest.mark.parametrize(("kwargs", "text"), [
    ({"T_d": -0.1}, "T_d must be finite and >= 0 s, got -0.1"),
    ({"T_d": math.nan}, "T_d must be finite and >= 0 s, got nan"),
    ({"tau_s": math.inf}, "tau_s must be finite and >= 0 s, got inf"),
    ({"tau_s": -1}, "tau_s must be finite and >= 0 s, got -1.0"),
    ({"delta_max": 0.0}, r"delta_max must be finite and > 0 rad \(or None: no limit\), got 0.0"),
    ({"delta_max": -0.5}, "delta_max must be finite and > 0 rad"),
    ({"tau_s": 0.1, "delta_rate_max": 0}, "delta_rate_max must be finite and > 0 rad/s"),
    ({"tau_s": 0.1, "delta_rate_max": -1.0}, "got -1.0"),
    ({"T_d": "0.2"}, "T_d must be a number in s, got '0.2'"),
    ({"tau_s": True}, "tau_s must be a number in s, got True"),
])
def test_bad_actuator_values_name_the_value_unit_and_range(kwargs, text):
    with pytest.raises(ActuatorError, match=text) as info:
        Actuator(**kwargs)
    assert isinstance(info.value, LazyVehError) and info.value.argument in kwargs


def test_a_rate_limit_without_a_lag_runs_on_the_kernel_only():
    act = Actuator(delta_rate_max=0.5)
    with pytest.raises(ActuatorError, match="delta_rate_max = 0.5 rad/s: the python-control "
                                            "actuator .* needs a lag tau_s > 0"):
        actuator_system(act)
    with pytest.raises(ActuatorError, match="command_response .* needs a lag"):
        command_response(act, [0.0, 1.0], [0.0, 1.0])


@pytest.mark.parametrize("order", [0, 11, 2.5, True, "6"])
def test_pade_order_outside_1_to_10_is_refused(order):
    with pytest.raises(ActuatorError, match="pade_order must be an integer from 1 to 10"):
        check_pade_order(order)
    with pytest.raises(ActuatorError, match="pade_order"):
        linear_system(Actuator(T_d=0.1), order)


def test_a_delay_longer_than_the_run_is_refused():
    check_delay_within(Actuator(T_d=0.2), 0.21)
    with pytest.raises(ActuatorError, match=r"T_d must be shorter than the run, 0.2 s, got 0.2"):
        check_delay_within(Actuator(T_d=0.2), 0.2)


def test_vehicle_carries_an_actuator_table(tmp_path):
    car = Vehicle.from_preset("chapter")
    assert car.actuator.ideal and car.actuator == Actuator()
    lazy = car.replace(actuator={"T_d": 0.2, "tau_s": 0.1})
    assert lazy.actuator == Actuator(0.2, 0.1) and Vehicle(**lazy.to_dict()) == lazy
    assert lazy != car and hash(lazy) != hash(car)
    body = "\n".join(f"{k} = {v!r}" for k, v in car.to_dict().items()
                     if k not in ("tire", "actuator") and v is not None)
    path = tmp_path / "car.toml"
    path.write_text(f"[vehicle]\n{body}\n[actuator]\nT_d = 0.2\ntau_s = 0.1\n"
                    "delta_max = 0.5\ndelta_rate_max = 0.7\n")
    assert Vehicle.from_toml(path).actuator == Actuator(0.2, 0.1, 0.5, 0.7)
    path.write_text(f"[vehicle]\n{body}\n[actuator]\nT_d = -1.0\n")
    with pytest.raises(VehicleParameterError, match=r"car.toml: \[actuator\] T_d must be finite"):
        Vehicle.from_toml(path)
    path.write_text(f"[vehicle]\n{body}\n[actuator]\ndelay = 0.1\n")
    with pytest.raises(VehicleParameterError, match=r"unknown actuator key\(s\) \['delay'\]"):
        Vehicle.from_toml(path)


def test_linear_system_is_the_pade_delay_times_the_lag():
    act = Actuator(T_d=0.2, tau_s=0.1)
    sys = linear_system(act, 4)
    num, den = ct.pade(0.2, 4)
    w = np.array([0.3, 3.0, 12.0])
    want = np.polyval(num, 1j * w) / np.polyval(den, 1j * w) / (1 + 0.1j * w)
    np.testing.assert_allclose([sys(1j * x) for x in w], want, rtol=1e-10)
    assert sys.state_labels == ["pade[0]", "pade[1]", "pade[2]", "pade[3]", "delta"]
    # the magnitude of a delay is 1: the Pade approximant's too
    np.testing.assert_allclose(np.abs(np.polyval(num, 1j * w) / np.polyval(den, 1j * w)), 1.0)


def test_nlsys_agrees_with_the_exact_delay_to_the_pade_error():
    """``ct.pade`` of the stated order against the delayed command as a known function of time."""
    act = Actuator(T_d=0.2, tau_s=0.1)
    t = np.linspace(0.0, 1.5, 76)
    cmd = 0.05 * np.sin(2.0 * t) ** 2   # smooth, from rest
    exact = command_response(act, t, cmd)
    # the lag's closed form while the delayed command is still the first one (zero)
    assert np.all(exact[t <= 0.2] == 0.0)
    errors = [float(np.max(np.abs(ct.forced_response(linear_system(act, n), t, cmd).outputs
                                  - exact))) for n in (1, 2, 4, 8)]
    # measured 9.0e-4, 9.4e-5, 8.9e-6, 8.6e-7 rad on a 0.05 rad command: falls with the order
    assert errors[0] > 5 * errors[1] > 25 * errors[2] > 125 * errors[3]
    assert errors[3] < 2e-6
    # the nonlinear system without limits is the linear one (its derivative, at a state)
    sys, lin = actuator_system(act, 4), linear_system(act, 4)
    x = np.linspace(-0.1, 0.1, lin.nstates)
    np.testing.assert_allclose(sys.dynamics(0.0, x, [0.03]), lin.A @ x + lin.B[:, 0] * 0.03,
                               rtol=1e-12)
    assert sys.state_labels == lin.state_labels


def test_limits_hold_the_lock_and_the_rate():
    act = Actuator(tau_s=0.05, delta_max=0.1, delta_rate_max=0.2)
    t = np.linspace(0.0, 1.2, 121)
    cmd = np.where(t < 0.8, 0.5, -0.5)
    exact = command_response(act, t, cmd, delta0=0.0)
    sys = actuator_system(act)
    resp = ct.input_output_response(sys, t, cmd, [0.0], **KW)
    np.testing.assert_allclose(resp.outputs, exact, atol=1e-7)
    # on the rate limit from rest to the lock in 0.5 s, then at the lock
    # on the rate limit from rest while (0.1 - delta)/tau_s > 0.2, to delta = 0.09 at 0.45 s,
    # then the lag's exponential onto the lock
    on = t <= 0.45
    np.testing.assert_allclose(exact[on], 0.2 * t[on], atol=1e-9)
    late = (t > 0.45) & (t < 0.8)
    np.testing.assert_allclose(exact[late], 0.1 - 0.01 * np.exp(-(t[late] - 0.45) / 0.05),
                               atol=1e-9)
    assert np.max(np.abs(exact)) <= 0.1 + 1e-12
    assert np.min(np.diff(exact) / np.diff(t)) >= -0.2 - 1e-6


def test_the_actuator_interconnects_with_the_plant():
    car = Vehicle.from_preset("chapter")
    plant = lateral_plant(car, 20.0)
    act = linear_system(Actuator(T_d=0.1, tau_s=0.1), 3)
    # joined by signal name: the actuator's output delta is the plant's input
    sys = ct.interconnect([act, plant], inputs=["delta_cmd"], outputs=["a_y"], check_unused=False)
    np.testing.assert_allclose(ct.dcgain(sys), ct.dcgain(plant["a_y", "delta"]), rtol=1e-10)
    assert sys.nstates == plant.nstates + 4


# -- the actuator in the closed-loop kernel and the laws that know it -------------------
CAR = Vehicle.from_preset("chapter")
LAZY = Actuator(T_d=0.2, tau_s=0.1)
#: The worn plant of issue 20's goal: C1 x 1.2, C2 x 0.8.
WORN = CAR.replace(cornering_stiffness_front=1.2 * CAR.cornering_stiffness_front,
                   cornering_stiffness_rear=0.8 * CAR.cornering_stiffness_rear)


#: The first half of the lane-change preset: line, clothoids 0 -> 0.02 -> 0 1/m.
HALF_LANE_CHANGE = roads.Road([roads.Line(5.0), roads.Clothoid(10.0, 0.0, 0.02),
                               roads.Clothoid(10.0, 0.02, 0.0)], name="half a lane change")


def test_kernel_with_the_actuator_runs_a_batch_as_each_car_alone_bit_for_bit():
    road = HALF_LANE_CHANGE
    act = Actuator(T_d=0.2, tau_s=0.1, delta_max=0.03, delta_rate_max=0.1)
    batch = follow_road(CAR, road, 22.0, law="inverse", feedback="lqr", actuator=act,
                        plant=[CAR, WORN], check=False)
    for i, p in enumerate((CAR, WORN)):
        one = follow_road(CAR, road, 22.0, law="inverse", feedback="lqr", actuator=act,
                          plant=p, check=False)
        for name in ("delta", "delta_cmd", "X", "Y", "psi"):
            assert np.array_equal(batch.response.outputs[name][i], one.response.outputs[name])
    # the limits hold in the run: the lock and the rate, and the command passes them
    assert np.max(np.abs(batch.delta)) <= 0.03 + 1e-12
    assert np.max(np.abs(np.diff(batch.delta)) / np.diff(batch.time)) <= 0.1 * (1 + 1e-6)
    assert np.all(batch.max_delta_cmd > 0.03) and np.all(batch.time_at_delta_rate_max > 0.1)


def test_the_delayed_lagged_actuator_against_solve_ivp_with_the_delayed_command_known():
    """The kernel against DOP853 on the plant with the lag's state, to 1e-6 m.

    The command of the open loop is known (the run's ``delta_cmd``, linear between
    samples, and the law's command before the run), so its delayed value is a
    function of time; the pieces end at its kinks.
    """
    road = HALF_LANE_CHANGE
    v = 15.0
    res = follow_road(CAR, road, v, law="inverse", actuator=LAZY)
    t = res.time
    bt, bv = res.feedforward.before
    tt, uu = np.concatenate([bt[:-1], t]), np.concatenate([bv[:-1], res.delta_cmd])
    a, b = state_matrices(CAR.params, v)

    def rhs(s, x):
        u = np.interp(s - LAZY.T_d, tt, uu)
        return global_frame_rhs(a, b, v, x[5], x) + [(u - x[5]) / LAZY.tau_s]

    x = np.append(np.asarray(res.response.states)[:, 0], bv[0])  # the lag at rest
    out = [x]
    kinks = np.union1d(t, np.clip(tt + LAZY.T_d, 0.0, t[-1]))
    for lo, hi in zip(kinks[:-1], kinks[1:], strict=True):
        x = solve_ivp(rhs, (lo, hi), x, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
        out.append(x)
    ref = np.array(out)[np.searchsorted(kinks, t)]
    assert np.max(np.abs(res.response.outputs["X"] - ref[:, 2])) < 1e-6
    assert np.max(np.abs(res.response.outputs["Y"] - ref[:, 3])) < 1e-6
    assert np.max(np.abs(res.delta - ref[:, 5])) < 1e-8


def test_goals_on_chapter_road_2_at_22_m_s_with_a_lazy_actuator():
    """Issue 20's goals: T_d = 0.2 s, tau_s = 0.1 s, no limits."""
    road = roads.chapter_road_2()
    ideal_run = follow_road(CAR, road, 22.0, law="inverse")
    ideal = ideal_run.max_cross_track_error
    ignores = follow_road(CAR, road, 22.0, law="inverse", actuator=LAZY, compensate=False)
    knows = follow_road(CAR, road, 22.0, law="inverse", actuator=LAZY)
    assert ideal == pytest.approx(0.0294, abs=1e-4)  # issue 20: 0.029 m today
    assert knows.max_cross_track_error < 2 * ideal  # measured 0.0307 m
    assert ignores.max_cross_track_error > 100 * ideal  # measured 6.6 m: off the road
    # the commanded steer leads the wheel's by the delay: the wheel is the ideal law's
    np.testing.assert_allclose(knows.delta, np.interp(knows.time, ideal_run.time,
                                                      ideal_run.delta), atol=1e-4)
    # inverse + LQR designed with the actuator, on the worn plant: the goal's test below
    # (with integral action; the tuned weights bryson={"delta": 0.015} gave 0.096 m)


def test_preview_looks_ahead_by_the_loops_whole_lag():
    road = roads.Road.from_preset("lane-change")
    tau = steering.preview_time(CAR, 15.0)
    ff = steering.feedforward(CAR, road, 15.0, np.linspace(0.0, 8.0, 801), "preview",
                              actuator=LAZY)
    assert ff.preview_time == pytest.approx(tau + 0.3, rel=1e-12)
    s_kappa = steering.curvature_gain(CAR, 15.0)
    np.testing.assert_allclose(ff.delta, road.curvature(np.clip(15.0 * (ff.time + tau + 0.3),
                                                                0.0, road.length)) / s_kappa)


@pytest.mark.parametrize(("kwargs", "error", "text"), [
    ({"actuator": Actuator(T_d=20.0)}, ActuatorError, "T_d must be shorter than the run"),
    ({"actuator": LAZY, "engine": "control", "feedback": "lqr"}, OptionError,
     "compensate with an actuator on engine 'control'"),
    ({"actuator": LAZY, "engine": "control"}, OptionError,
     "engine with an actuator must be one of 'fast'"),
    ({"actuator": "lazy"}, TypeError, "actuator must be an Actuator or None"),
])
def test_follow_refuses_an_actuator_it_cannot_run(kwargs, error, text):
    with pytest.raises(error, match=text):
        follow_road(CAR, roads.Road.from_preset("lane-change"), 15.0, law="inverse", **kwargs)


def test_follow_cli_with_an_actuator_prints_the_command_and_the_limits(capsys):
    argv = ["follow", "--road", "lane-change", "--vx", "15", "--law", "inverse",
            "--feedback", "lqr", "--delay", "0.2", "--lag", "0.1"]
    assert main(argv + ["--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["actuator"] == LAZY.to_dict() and data["units"]["max_delta_cmd"] == "rad"
    assert data["max_delta_cmd"] > data["max_delta"] > 0
    assert main(argv[:-4] + ["--delay", "-1"]) == 2
    assert capsys.readouterr().err.strip() == (
        "lazyveh-ctrl: error: --delay must be finite and >= 0 s, got -1.0")


def test_steer_max_bounds_the_simulated_steer_unless_no_actuator_limits(capsys):
    """Issue 20: ``follow --no-check --tire fiala --mu 0.9`` printed a steer far above its
    ``--steer-max 30 deg``; now the limit saturates the actuator in the run."""
    argv = ["follow", "--road", "lane-change", "--vx", "30", "--law", "static", "--feedback",
            "lqr", "--tire", "fiala", "--mu", "0.9", "--no-check", "--format", "json"]
    assert main(argv + ["--no-actuator-limits"]) == 0
    ideal = json.loads(capsys.readouterr().out)
    assert math.degrees(ideal["max_delta"]) > 60 and ideal["actuator_limits"] == "off"
    assert main(argv) == 0
    limited = json.loads(capsys.readouterr().out)
    assert limited["actuator_limits"] == "enforced"
    # the lock bounds the wheel (the anti-windup keeps the LQR's command off it: 23.2 deg)
    assert math.degrees(limited["max_delta"]) <= 30.0 + 1e-9
    assert limited["actuator"]["delta_max"] == pytest.approx(math.radians(30.0))
    # a run inside the limits is the ideal actuator's, bit for bit
    road = roads.Road.from_preset("lane-change")
    inside = follow_road(CAR, road, 15.0, law="inverse", feedback="lqr")
    off = follow_road(CAR, road, 15.0, law="inverse", feedback="lqr", actuator_limits=False)
    assert inside.actuator_limits == "not reached" and inside.actuator is None
    assert np.array_equal(inside.delta, off.delta)


def test_lane_change_binds_a_5_deg_s_rate_limit(capsys):
    """The lane-change preset at 15 m/s asks for about 12 deg/s (inverse + LQR)."""
    base = ["follow", "--road", "lane-change", "--vx", "15", "--law", "inverse", "--no-check"]
    assert main(base + ["--feedback", "lqr", "--format", "json"]) == 0
    free = json.loads(capsys.readouterr().out)
    assert 11.0 < math.degrees(free["max_delta_rate"]) < 13.0  # measured 11.7 deg/s
    for feedback in ("none", "lqr"):
        assert main(base + ["--feedback", feedback, "--steer-rate-max", "5"]) == 0
        out = capsys.readouterr().out
        assert "ON A STEER LIMIT" in out and "max steer rate                5 deg/s" in out


def test_engine_control_runs_the_pade_actuator_and_agrees_with_the_kernel():
    """follow_road(engine='control'): ct.input_output_response with the actuator's nlsys
    (ct.pade of order 6) between the controller and the plant, against the kernel's exact
    delay: they agree to the Pade error (measured 2.0e-6 m, 1.8e-5 rad of a 0.059 rad steer)."""
    road = roads.Road([roads.Clothoid(4.0, 0.0, 0.02)], name="bend")
    act = Actuator(T_d=0.1, tau_s=0.05)
    kw = {"law": "inverse", "feedback": "lqr", "actuator": act, "compensate": False,
          "check": False}
    fast = follow_road(CAR, road, 10.0, **kw)
    ctl = follow_road(CAR, road, 10.0, engine="control",
                      solve_ivp_kwargs={"rtol": 1e-7, "atol": 1e-7}, **kw)
    assert np.max(np.abs(ctl.response.outputs["Y"] - fast.response.outputs["Y"])) < 1e-5
    assert np.max(np.abs(ctl.delta - fast.delta)) < 1e-4 < np.max(np.abs(fast.delta))


def test_a_design_that_knows_an_actuator_keeps_its_model_on_an_ideal_plant():
    road = roads.Road.from_preset("lane-change")
    design = steering.lqr_schedule(CAR, actuator=LAZY)
    run = follow_road(CAR, road, 15.0, law="inverse", feedback="lqr", design=design)
    ideal = follow_road(CAR, road, 15.0, law="inverse", feedback="lqr")
    assert run.actuator is None and not np.array_equal(run.delta, ideal.delta)
    assert run.max_cross_track_error < 0.05


def test_steer_rate_limit_is_enforced_along_a_speed_profile_too():
    from lazyveh_ctrl import speed_profile

    prof = speed_profile.table([0.0, HALF_LANE_CHANGE.length], [15.0, 16.0])
    kw = {"law": "inverse", "feedback": "lqr", "delta_rate_max": math.radians(5.0),
          "check": False}
    free = follow_road(CAR, HALF_LANE_CHANGE, prof, actuator_limits=False, **kw)
    limited = follow_road(CAR, HALF_LANE_CHANGE, prof, **kw)
    assert math.degrees(free.max_delta_rate) > 5.5
    assert limited.actuator_limits == "enforced" and limited.time_at_delta_rate_max > 0
    assert math.degrees(limited.max_delta_rate) == pytest.approx(5.0, rel=1e-9)


def test_the_metrics_only_kernel_runs_the_actuator_as_follow_road_does():
    from lazyveh_ctrl import sweep

    kw = {"road": HALF_LANE_CHANGE, "v_x": 15.0, "law": "inverse", "feedback": "lqr",
          "actuator": LAZY}
    spread = {"cornering_stiffness_front": 0.1, "cornering_stiffness_rear": 0.1}
    fast = sweep("follow", CAR, spread=spread, n=3, seed=5, **kw)
    slow = sweep("follow", CAR, spread=spread, n=3, seed=5, backend="follow_road", **kw)
    for a, b in zip(fast.records, slow.records, strict=True):
        assert a["max_cross_track_error"] == pytest.approx(b["max_cross_track_error"],
                                                           rel=1e-12)
        assert a["max_delta"] == pytest.approx(b["max_delta"], rel=1e-12)


def test_a_delayed_lagged_actuator_along_a_constant_speed_profile_is_the_constant_speed_run():
    from lazyveh_ctrl import speed_profile

    act = Actuator(T_d=0.05, tau_s=0.05)
    kw = {"law": "inverse", "feedback": "lqr", "actuator": act, "compensate": False}
    prof = speed_profile.table([0.0, HALF_LANE_CHANGE.length], [15.0, 15.0])
    along = follow_road(CAR, HALF_LANE_CHANGE, prof, **kw)
    const = follow_road(CAR, HALF_LANE_CHANGE, 15.0, **kw)
    for name in ("X", "Y"):
        end = along.response.outputs[name][-1] - const.response.outputs[name][-1]
        assert abs(end) < 1e-6
    # the max over two grids (the profile's, and one whose step divides T_d): 6e-6 m apart
    assert along.max_cross_track_error == pytest.approx(const.max_cross_track_error, rel=1e-3)
    # the laws that know the actuator run along a speed profile too (test_follow_profile.py)


def test_a_loop_the_delay_destabilises_diverges_with_the_time_and_the_bound(capsys):
    """The LQR that ignores T_d = 0.2 s, tau_s = 0.1 s is unstable at 22 m/s (its delay
    margin is below 0, test_margins): the run stops at the divergence bound, exit 3."""
    from lazyveh_ctrl.errors import DivergenceError

    with pytest.raises(DivergenceError, match=r"v_y passed the divergence bound|passed 1000"):
        follow_road(CAR, roads.chapter_road_2(), 22.0, law="inverse", feedback="lqr",
                    actuator=LAZY, compensate=False)
    code = main(["follow", "--road", "chapter-road-2", "--vx", "22", "--law", "inverse",
                 "--feedback", "lqr", "--delay", "0.2", "--lag", "0.1", "--ignore-actuator"])
    assert code == 3 and "diverged at t = 6.1 s" in capsys.readouterr().out


# --- the LQR's anti-windup on a limited actuator (issue 20 leftovers, helper loop) ---

def _lane_change_limited(plant=None, act=None, feedback="lqr", road=None):
    road = road or roads.Road.from_preset("lane-change")
    act = act or Actuator(delta_max=math.radians(30.0), delta_rate_max=math.radians(5.0))
    return follow_road(CAR, road, 15.0, law="inverse", feedback=feedback, actuator=act,
                       check=False, plant=plant)


def test_the_anti_windup_keeps_the_limited_lqr_on_the_lane_change(monkeypatch):
    """On the lane change at 15 m/s with a 5 deg/s rate limit the LQR wound its command up
    to 855 deg and left the road (22.3 m); with the model-recovery anti-windup it does at
    least as well as the open-loop law, its command inside the lock."""
    lqr = _lane_change_limited()
    open_loop = _lane_change_limited(feedback=None)
    assert lqr.time_at_delta_rate_max > 0.25  # the limit binds (31.8 %)
    # measured 1.61 m against the open loop's 3.60 m (and the static law's 1.54 m)
    assert lqr.max_cross_track_error <= open_loop.max_cross_track_error
    assert not lqr.left_road()
    assert lqr.max_delta_cmd <= math.radians(30.0)  # 5.5 deg
    # without it (the compensator's gain the LQR's own: x_w drops out of the law)
    monkeypatch.setattr(steering, "WINDUP_STEER_BOUND", 1.0)
    wound = _lane_change_limited()
    assert wound.left_road() and wound.max_delta_cmd > math.radians(300.0)


def test_the_anti_windup_with_a_lag_and_the_lqr_that_knows_it():
    """A lag of 0.1 s before the 5 deg/s rate limit: the LQR designed with the lag (its
    model of the actuator runs on its own output) wound up to 618 deg and left the road
    (29.9 m); now 0.610 m, as the open loop's 0.611 m. The compensator copies the lag."""
    act = Actuator(tau_s=0.1, delta_max=math.radians(30.0), delta_rate_max=math.radians(5.0))
    lqr = _lane_change_limited(act=act)
    open_loop = _lane_change_limited(act=act, feedback=None)
    assert lqr.time_at_delta_rate_max > 0.2
    assert lqr.max_cross_track_error <= open_loop.max_cross_track_error
    assert lqr.max_delta_cmd <= math.radians(30.0)  # 5.6 deg
    assert np.size(lqr.gain) == 4 + 1  # the LQR knows the lag (one model state)
    half = HALF_LANE_CHANGE
    both = _lane_change_limited(plant=[CAR, WORN], road=half, act=act)
    alone = _lane_change_limited(plant=WORN, road=half, act=act)
    assert np.array_equal(both.delta_cmd[1], np.ravel(alone.delta_cmd))


def test_the_anti_windup_with_a_delay_before_the_limits():
    """T_d = 0.1 s, tau_s = 0.1 s, 5 deg/s: the LQR that knows them wound up to 377 deg
    (30.6 m); the compensator's own command reaches its copy of the plant T_d late, as the
    real one does: 0.582 m against the open loop's 0.930 m."""
    act = Actuator(T_d=0.1, tau_s=0.1, delta_max=math.radians(30.0),
                   delta_rate_max=math.radians(5.0))
    lqr = _lane_change_limited(act=act)
    open_loop = _lane_change_limited(act=act, feedback=None)
    assert lqr.time_at_delta_rate_max > 0.2
    assert lqr.max_cross_track_error <= open_loop.max_cross_track_error
    assert lqr.max_delta_cmd <= math.radians(30.0)  # 5.3 deg


def test_the_anti_windup_runs_a_batch_as_each_car_alone_and_is_silent_off_the_limits(
        monkeypatch):
    half = HALF_LANE_CHANGE
    both = _lane_change_limited(plant=[CAR, WORN], road=half)
    for i, car in enumerate((CAR, WORN)):
        alone = _lane_change_limited(plant=car, road=half)
        assert alone.time_at_delta_rate_max > 0.25
        assert np.array_equal(both.delta_cmd[i], np.ravel(alone.delta_cmd))
        assert np.array_equal(both.response.states[:, i], np.squeeze(alone.response.states))
    # limits the run never reaches: the compensator's states stay 0 and the run is the
    # one without it, bit for bit
    wide = Actuator(delta_max=1.0, delta_rate_max=10.0)
    quiet = _lane_change_limited(act=wide, road=half)
    monkeypatch.setattr(steering, "anti_windup", lambda *a, **k: None)
    plain_run = _lane_change_limited(act=wide, road=half)
    assert np.array_equal(quiet.delta_cmd, plain_run.delta_cmd)
    assert np.array_equal(quiet.response.states, plain_run.response.states)


# --- the worn plant's goal: integral action (issue 20 leftovers, helper loop) ---

def test_goal_worn_plant_inverse_and_lqr_with_integral_action_within_0_1_m():
    """Chapter car, road 2 at 22 m/s, T_d 0.2 s, tau_s 0.1 s, plant C1 x 1.2, C2 x 0.8: the
    design with the actuator leaves the arc's offset standing (0.122 m, decaying slowly);
    with the integral of the cross-track error (Bryson: e_y's bound for 1 s) 0.024 m."""
    road = roads.chapter_road_2()
    runs = [follow_road(CAR, road, 22.0, law="inverse", feedback="lqr", actuator=LAZY,
                        design=steering.lqr_schedule(CAR, actuator=LAZY, integral=integral),
                        plant=WORN, check=False) for integral in (False, True)]
    static, integral = (r.max_cross_track_error for r in runs)
    assert static > 0.1  # 0.122 m
    assert integral < 0.1  # 0.0239 m
    assert not runs[1].left_road() and abs(runs[1].final_heading_error) < 1e-3
    # its loop is stable with margin to spare at the run's speed (the margins carry the
    # integral): 0.043 s at 20 m/s
    design = runs[1].options.design
    assert design.integral and design.gains.shape[1] == 4 + 2 + 1
    from lazyveh_ctrl.margins import loop_margins
    assert 0.0 < float(loop_margins(CAR, 22.0, design=design, actuator=LAZY).delay_margin[0])


def test_integral_action_runs_a_batch_as_each_car_alone_and_holds_on_a_limit():
    act = Actuator(T_d=0.2, tau_s=0.1, delta_max=0.03, delta_rate_max=0.1)
    design = steering.lqr_schedule(CAR, actuator=act, integral=True)
    kw = {"law": "inverse", "feedback": "lqr", "actuator": act, "design": design,
          "check": False}
    batch = follow_road(CAR, HALF_LANE_CHANGE, 22.0, plant=[CAR, WORN], **kw)
    for i, p in enumerate((CAR, WORN)):
        one = follow_road(CAR, HALF_LANE_CHANGE, 22.0, plant=p, **kw)
        for name in ("delta", "delta_cmd", "X", "Y"):
            assert np.array_equal(batch.response.outputs[name][i], one.response.outputs[name])
    assert np.all(batch.time_at_delta_rate_max > 0.1)
    # the paths without the integral refuse it, naming it
    with pytest.raises(OptionError, match="integral action"):
        follow_road(CAR, HALF_LANE_CHANGE, 22.0, law="inverse", feedback="lqr",
                    design=steering.lqr_schedule(CAR, integral=True), engine="control",
                    check=False)
    with pytest.raises(OptionError, match="integral action"):
        _ = design.schedule


def test_integral_flag_runs_the_lqr_with_integral_action(capsys):
    """``follow --integral``: the design of ``lqr_schedule(integral=True)``, bit for bit;
    ``margins --integral``: its margins. Without ``--feedback lqr`` one line, exit 2."""
    road = roads.Road.from_preset("lane-change")
    argv = ["follow", "--road", "lane-change", "--vx", "15", "--law", "inverse", "--feedback",
            "lqr", "--format", "json"]
    assert main(argv + ["--integral"]) == 0
    out = json.loads(capsys.readouterr().out)
    design = steering.lqr_schedule(CAR, integral=True)
    lib = follow_road(CAR, road, 15.0, law="inverse", feedback="lqr", design=design)
    assert out["integral"] and lib.to_dict()["integral"]
    assert out["max_cross_track_error"] == lib.max_cross_track_error
    assert out["gain"] == lib.gain.tolist() and len(out["gain"]) == 5
    # the option: the default design with integral action, the same run
    opt = follow_road(CAR, road, 15.0, law="inverse", feedback="lqr", integral=True)
    assert np.array_equal(opt.delta, lib.delta)
    plain_run = follow_road(CAR, road, 15.0, law="inverse", feedback="lqr")
    assert not plain_run.to_dict()["integral"] and not np.array_equal(plain_run.delta, lib.delta)
    assert main(argv[:-4] + ["--integral"]) == 2
    assert capsys.readouterr().err.strip() == (
        "lazyveh-ctrl: error: --integral needs --feedback 'lqr' (integral action is the LQR's, "
        "on the cross-track error), got --feedback None")
    with pytest.raises(OptionError, match="integral=True with a design without integral"):
        follow_road(CAR, road, 15.0, law="inverse", feedback="lqr", integral=True,
                    design=steering.lqr_schedule(CAR))
    from lazyveh_ctrl.margins import loop_margins

    assert main(["margins", "--vx", "20", "--delay", "0.2", "--lag", "0.1", "--integral",
                 "--format", "json"]) == 0
    got = json.loads(capsys.readouterr().out)
    act = Actuator(T_d=0.2, tau_s=0.1)
    ref = loop_margins(CAR, 20.0, design=steering.lqr_schedule(CAR, actuator=act,
                                                              integral=True), actuator=act)
    assert got["delay_margin"][0] == pytest.approx(float(ref.delay_margin[0]), rel=1e-12)
    assert "integral action" in got["design"]
    assert 0.0 < got["delay_margin"][0] < 0.06  # 0.043 s: the integral costs delay margin



def test_the_anti_windup_states_against_solve_ivp():
    """An independent engine for the anti-windup (issue 20 leftovers): DOP853 on the plant in
    the global frame, the lag with its lock and rate limit, the LQR's model of the lag and
    the compensator's five states, the path errors from the pose and the road's reference
    point at v_x t (the kernel integrates them in the road's frame), piece by piece between
    the samples (the feed-forward is linear in between). Lane change's first half at
    15 m/s, tau_s 0.1 s, 5 deg/s: the limit binds 75 % of the run and the compensator's
    states reach 0.49 m/s. The kernel converges to it: at its default two RK4 steps per
    0.02 s sample 1.9e-4 m (a clamp switching inside a step costs RK4 its order), at eight
    2.4e-7 m, 4.6e-8 rad in the wheel steer and 2.6e-8 rad in the command (which holds
    -K_w x_w: the compensator's states)."""
    from lazyveh_ctrl.core import geometry
    from lazyveh_ctrl.follow import follow_options, prepare_follow, run_follow

    act = Actuator(tau_s=0.1, delta_max=math.radians(30.0), delta_rate_max=math.radians(5.0))
    road, v = HALF_LANE_CHANGE, 15.0
    runs = []
    for substeps in (2, 8):
        setup = prepare_follow(CAR, road, v, follow_options(
            law="inverse", feedback="lqr", actuator=act, check=False, dt=0.02,
            substeps=substeps))
        runs.append(run_follow(setup))
    stages = setup.kernel.actuator
    (aw, bw, kw, kaw), (am, bm, km) = stages.windup, stages.model
    assert stages.read is None and runs[1].time_at_delta_rate_max > 0.7
    t, ff, eref = setup.timepts, setup.feedforward.delta, setup.error_ref
    gain = setup.gain[:4]
    a, b = state_matrices(CAR.params, v)
    tau, dmax, rmax = act.tau_s, act.delta_max, act.delta_rate_max
    n_m = len(bm)

    def parts(s, x, k):
        vy, r, px, py, psi, wheel = x[:6]
        xm, xw = x[6:6 + n_m], x[6 + n_m:]
        rx, ry, th, kr = (float(q) for q in geometry.evaluate(road.pieces,
                                                                min(v * s, road.length)))
        dx, dy = px - rx, py - ry
        ex, ey = dx * math.cos(th) + dy * math.sin(th), -dx * math.sin(th) + dy * math.cos(th)
        xd, yd = v * math.cos(psi) - vy * math.sin(psi), v * math.sin(psi) + vy * math.cos(psi)
        eyd = -xd * math.sin(th) + yd * math.cos(th) - v * kr * ex
        e = np.array([ey, eyd, math.remainder(psi - th, 2 * math.pi), r - v * kr])
        w = (s - t[k]) / (t[k + 1] - t[k])
        d_ff = ff[k] * (1 - w) + ff[k + 1] * w
        cmd = d_ff - gain @ (e - eref[:, k] * (1 - w) - eref[:, k + 1] * w) - kw @ xw - km @ xm
        fb = cmd - d_ff + kaw @ xw  # the LQR's own output drives its model of the lag
        u = min(max(cmd, -dmax), dmax)
        free = (u - wheel) / tau
        rate = min(max(free, -rmax), rmax)
        took = (u - cmd) / tau + (rate - free)  # what the limits took from the lag's rate
        return [*global_frame_rhs(a, b, v, wheel, x), rate, *(am @ xm + bm * fb),
                *(aw @ xw + bw * took)], cmd

    x = np.concatenate([np.asarray(runs[0].response.states)[:, 0], np.zeros(1 + n_m + 5)])
    ref, cmd = [x], []
    for k in range(t.size - 1):
        cmd.append(parts(t[k], x, k)[1])
        x = solve_ivp(lambda s, y, k=k: parts(s, y, k)[0], (t[k], t[k + 1]), x,
                      method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]
        ref.append(x)
    ref = np.array(ref).T
    cmd.append(parts(t[-1], x, t.size - 2)[1])
    assert np.max(np.abs(ref[6 + n_m:])) > 0.3  # the compensator acted
    errors = [max(np.max(np.abs(run.response.outputs[n] - ref[i])) for i, n in
                  ((2, "X"), (3, "Y"))) for run in runs]
    assert errors[0] < 5e-4 and errors[1] < 2e-6 and errors[0] > 30 * errors[1]
    assert np.max(np.abs(runs[1].delta - ref[5])) < 2e-7
    assert np.max(np.abs(runs[1].delta_cmd - cmd)) < 2e-7


def test_the_anti_windup_along_a_speed_profile(monkeypatch):
    """The anti-windup scheduled on the speed (K_aw at SCHEDULE_V_X, linear between; A(v_x) at
    every stage), as the LQR's gains are: along a profile the limited LQR wound up to 738 deg
    and left the road (17.2 m on the lane change, 14 -> 18 m/s, 5 deg/s); now 1.99 m with its
    command at 6 deg, against the open loop's 4.80 m. On a constant profile at a scheduling
    speed it is the constant-speed run (3e-12 m)."""
    from lazyveh_ctrl import speed_profile

    act = Actuator(delta_max=math.radians(30.0), delta_rate_max=math.radians(5.0))
    kw = {"law": "inverse", "actuator": act, "check": False}
    half = HALF_LANE_CHANGE
    const = follow_road(CAR, half, 16.0, feedback="lqr", **kw)
    flat = follow_road(CAR, half, speed_profile.table([0.0, half.length], [16.0, 16.0]),
                       feedback="lqr", **kw)
    assert const.time_at_delta_rate_max > 0.5
    for name in ("X", "Y"):
        assert abs(flat.response.outputs[name][-1] - const.response.outputs[name][-1]) < 1e-9
    lane = roads.Road.from_preset("lane-change")
    ramp = speed_profile.table([0.0, lane.length], [14.0, 18.0])
    held = follow_road(CAR, lane, ramp, feedback="lqr", **kw)
    open_loop = follow_road(CAR, lane, ramp, **kw)
    assert held.max_cross_track_error <= open_loop.max_cross_track_error  # 1.99 <= 4.80 m
    assert not held.left_road() and held.max_delta_cmd <= math.radians(30.0)
    monkeypatch.setattr(steering, "WINDUP_STEER_BOUND", 1.0)  # x_w drops out of the law
    wound = follow_road(CAR, lane, ramp, feedback="lqr", **kw)
    assert wound.left_road() and wound.max_delta_cmd > math.radians(300.0)


@pytest.mark.parametrize("law", ["static", "preview", "inverse"])
def test_no_run_prints_a_steer_above_steer_max_unless_no_actuator_limits(law, tmp_path, capsys):
    """Issue 20's Done means: ``--steer-max`` bounds the simulated steer. Every law with
    every feedback (none, LQR, MPC) on half the lane change at 15 m/s, which asks for
    3.7-4.4 deg: with ``--steer-max 2`` the printed max steer is at most 2 deg and the run
    says it is on the limit (the MPC holds the limit in its own constraints and said
    'not reached' before); ``--no-actuator-limits`` prints the steer above it."""
    road = HALF_LANE_CHANGE.write_toml(tmp_path / "half.toml")
    argv = ["follow", "--road", str(road), "--vx", "15", "--law", law, "--no-check",
            "--steer-max", "2"]

    def max_steer(out):
        line = next(x for x in out.splitlines() if x.strip().startswith("max steer "))
        return float(line.split()[2])

    for feedback in ("none", "lqr", "mpc"):
        assert main(argv + ["--feedback", feedback]) == 0
        out = capsys.readouterr().out
        assert max_steer(out) <= 2.0 and "ON A STEER LIMIT" in out, (feedback, out)
        assert float(next(x for x in out.splitlines() if "time at the steer limit" in x)
                     .split()[-2]) > 10.0  # % of the run (36-55 % measured)
    assert main(argv + ["--feedback", "none", "--no-actuator-limits"]) == 0
    out = capsys.readouterr().out
    assert max_steer(out) > 3.0 and "ON A STEER LIMIT" not in out


def test_sweep_records_keep_the_steer_within_steer_max():
    """The sweep's records bound the steer as follow_road does (every car on the lock)."""
    from lazyveh_ctrl import sweep

    lock = math.radians(2.0)
    res = sweep("follow", CAR, road=HALF_LANE_CHANGE, v_x=15.0, law="inverse", feedback="lqr",
                delta_max=lock, check=False, spread={"cornering_stiffness_front": 0.1}, n=3,
                seed=1)
    assert res.limited == (0, 1, 2)
    # every car reached the lock without it (SweepResult.limited) and ran again on it
    assert all(rec["max_delta"] <= lock for rec in res.records)


def test_the_tutorials_lane_change_table_is_the_reproduce_rows():
    """docs/tutorials/steering_loop.rst's table of every law on the 5 deg/s lane change: its
    limited errors and times on the limit are the ``reproduce`` rows to their printed digits
    (docs/reproduction.md, which tests/test_report.py keeps equal to the computed rows)."""
    from pathlib import Path

    docs = Path(__file__).resolve().parents[1] / "docs"
    tut = (docs / "tutorials" / "steering_loop.rst").read_text(encoding="utf-8")
    table = tut[tut.index("law      feedback  error [m]"):]
    table = {tuple(line.split()[:2]): line.split()[2:4]
             for line in table.splitlines()[2:11]}
    md = [line for line in (docs / "reproduction.md").read_text(encoding="utf-8").splitlines()
          if line.startswith("| Beyond the chapter")]

    def row(text, after=0):  # the computed cell of the row naming text (or the one after)
        i = next(i for i, line in enumerate(md) if text in line)
        return float(md[i + after].split(" | ")[2].split()[0])

    for law in ("static", "preview", "inverse"):
        for fb in ("none", "lqr"):
            name = {"none": f"{law} law alone",
                    "lqr": f"{law} law + LQR"}[fb] if law != "inverse" else {
                "none": "steer-rate limit, inverse law alone",
                "lqr": "the same, inverse + LQR"}[fb]
            err, on = (float(x) for x in table[law, fb])
            assert row(name) == pytest.approx(err, abs=0.005 + 1e-12), (law, fb)
            frac = (row("inverse law's open-loop run") if (law, fb) == ("inverse", "none")
                    else row(name, after=1))
            assert 100 * frac == pytest.approx(on, abs=0.05 + 1e-9), (law, fb)
