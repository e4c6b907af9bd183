"""The steering actuator (issue 20): delay, lag, limits; python-control system; checks."""

import math

import control as ct
import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, lateral_plant
from lazyveh_ctrl.actuator import (
    Actuator,
    ActuatorError,
    actuator_system,
    check_delay_within,
    check_pade_order,
    command_response,
    linear_system,
)
from lazyveh_ctrl.errors import LazyVehError, VehicleParameterError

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
    ({"delta_rate_max": 0.5}, "delta_rate_max = 0.5 rad/s limits .* needs a lag tau_s > 0"),
    ({"T_d": "0.2"}, "T_d must be a number in s, got '0.2'"),
    ({"tau_s": True}, "tau_s must be a number in s, got True"),
])
def test_bad_actuator_values_name_the_value_unit_and_range(kwargs, text):
    with pytest.raises(ActuatorError, match=text) as info:
        Actuator(**kwargs)
    assert isinstance(info.value, LazyVehError) and info.value.argument in kwargs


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
                     if k not in ("tire", "actuator"))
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
    # the nonlinear system without limits is the linear one
    sys = actuator_system(act, 4)
    resp = ct.input_output_response(sys, t, cmd, np.zeros(sys.nstates), **KW)
    lin = ct.forced_response(linear_system(act, 4), t, cmd).outputs
    np.testing.assert_allclose(resp.outputs, lin, atol=1e-9)
    assert sys.state_labels == linear_system(act, 4).state_labels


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
