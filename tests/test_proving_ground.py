"""The virtual proving ground (issue 21): each standard test against an independent path."""

import json
import math

import control as ct
import numpy as np
import pytest
from reference import piecewise_dop853
from scipy.optimize import brentq

from lazyveh_ctrl import Vehicle, lateral_plant
from lazyveh_ctrl.cli import main
from lazyveh_ctrl.errors import OperatingPointError, OptionError, VehicleParameterError
from lazyveh_ctrl.nonlinear import handling_diagram, nonlinear_steady_state
from lazyveh_ctrl.proving_ground import (
    DEFAULT_STEERING_RATIO,
    ISO7401_SPEED,
    frequency_response,
    obstacle_avoidance,
    run_test,
    sine_with_dwell,
    steady_state_circle,
    step_steer,
)
from lazyveh_ctrl.tires import Tire

CAR = Vehicle.from_preset("chapter")
OVERSTEER = Vehicle.from_preset("oversteer-demo")


# -- ISO 7401 step steer ----------------------------------------------------------------------
def ramp_response(g, t0, ramp, height):
    """The response of ``g`` to a steer ramp from ``t0`` over ``ramp`` to ``height``, in
    closed form: partial fractions of ``G(s)/s^2`` (no simulation).

    ``G(s)/s^2 = G(0)/s^2 + G'(0)/s + sum_i c_i/(s - p_i)`` with
    ``c_i = N(p_i)/(p_i^2 D'(p_i))`` at the (distinct) poles; its inverse is the
    ramp response ``q(t)``, and the input is ``height/ramp (ramp(t - t0) -
    ramp(t - t0 - ramp))``. Returns ``y(t)`` and ``y'(t)`` as functions.
    """
    num, den = np.poly1d(g.num[0][0]), np.poly1d(g.den[0][0])
    num, den = num / den.coeffs[0], den / den.coeffs[0]
    poles = den.roots
    c = num(poles) / (poles**2 * den.deriv()(poles))
    g0 = num(0.0) / den(0.0)
    g1 = (num.deriv()(0.0) * den(0.0) - num(0.0) * den.deriv()(0.0)) / den(0.0) ** 2

    def q(t):
        t = np.maximum(t, 0.0)
        return np.where(t > 0, g0 * t + g1 + np.sum(c[:, None] * np.exp(np.outer(poles, t)),
                                                     axis=0).real, 0.0)

    def dq(t):
        t = np.maximum(t, 0.0)
        return np.where(t > 0, g0 + np.sum((c * poles)[:, None] * np.exp(np.outer(poles, t)),
                                           axis=0).real, 0.0)

    k = height / ramp

    def y(t):
        t = np.atleast_1d(t)
        return (k * (q(t - t0) - q(t - t0 - ramp))).reshape(np.shape(t)).squeeze()[()]

    def dy(t):
        t = np.atleast_1d(t)
        return (k * (dq(t - t0) - dq(t - t0 - ramp))).reshape(np.shape(t)).squeeze()[()]

    return y, dy


def closed_form_times(car, v, a_y, rise):
    """Response and peak response times of r and a_y from the closed form (brentq)."""
    ramp, t0 = rise / 0.8, 0.5
    plant = lateral_plant(car, v)
    delta = a_y / float(ct.dcgain(plant["a_y", "delta"]))
    t50 = t0 + ramp / 2
    dense = np.linspace(t0, t0 + 4.0, 4001)
    out = {}
    for sig in ("r", "a_y"):
        y, dy = ramp_response(ct.tf(plant[sig, "delta"]), t0, ramp, delta)
        final = float(ct.dcgain(plant[sig, "delta"])) * delta
        k = int(np.argmax(y(dense) >= 0.9 * final))
        out[f"response_time_{sig}"] = brentq(lambda t, y=y, level=0.9 * final: y(t) - level,
                                             dense[k - 1], dense[k], xtol=1e-12) - t50
        slope = dy(dense)
        down = np.flatnonzero((slope[:-1] > 0) & (slope[1:] <= 0) & (y(dense[:-1]) > final))
        if down.size:
            j = down[0]
            out[f"peak_response_time_{sig}"] = brentq(dy, dense[j], dense[j + 1],
                                                      xtol=1e-12) - t50
        else:
            out[f"peak_response_time_{sig}"] = math.nan
    return out


def test_step_steer_response_times_match_the_closed_form(random_cars):
    """ISO 7401 response and peak response times within 1 ms of the transfer function's
    closed-form ramp response, on 20 seeded random cars (the times read off the fast
    engine's run, against partial fractions and brentq)."""
    cars = [c for c in random_cars(40, spread=0.3) if c.stability_factor > 0][:20]
    assert len(cars) == 20
    peaks = 0
    for car in cars:
        res = step_steer(car)
        ref = closed_form_times(car, ISO7401_SPEED, 4.0, 0.15)
        for name, want in ref.items():
            got = res[name]
            if math.isnan(want):
                assert math.isnan(got), (car, name)
            else:
                peaks += name.startswith("peak")
                assert abs(got - want) < 1e-3, (car, name, got, want)
    assert peaks >= 20  # the peaks were compared, not only found missing


def test_step_steer_gains_and_tb_factor_are_the_steady_state():
    res = step_steer(CAR)
    g = lateral_plant(CAR, ISO7401_SPEED)
    s_r, s_beta = (float(ct.dcgain(g[s, "delta"])) for s in ("r", "beta"))
    assert res["yaw_rate_gain"] == pytest.approx(s_r, rel=1e-9)
    assert res["lateral_acceleration_gain"] == pytest.approx(
        float(ct.dcgain(g["a_y", "delta"])), rel=1e-9)
    beta = s_beta * res.conditions["delta"]
    assert res["sideslip"] == pytest.approx(beta, rel=1e-9)
    assert res["tb_factor"] == pytest.approx(res["peak_response_time_r"] * beta, rel=1e-9)
    assert res.conditions["delta"] * res["lateral_acceleration_gain"] == pytest.approx(4.0)
    # the steer's 10-90 % rise is the 0.15 s asked for
    t, d = res.response.time, res.response.inputs["delta"] / res.conditions["delta"]
    rise = np.interp(0.9, d[t < 1], t[t < 1]) - np.interp(0.1, d[t < 1], t[t < 1])
    assert rise == pytest.approx(0.15, abs=1e-9)
    assert res.passed is None and res.verdicts == ()


def test_step_steer_of_a_first_order_dominated_car_follows_the_chapter_lag():
    """The oversteer demo car at 80 km/h has one slow real pole (12x slower than the
    other); its yaw-rate response time is within 10 % of a first-order lag of time
    constant tau_r = -G'(0)/G(0), while the chapter car (complex poles) is not
    first-order: its response time differs from that prediction by more."""
    poles = np.sort(np.abs(lateral_plant(OVERSTEER, ISO7401_SPEED).poles().real))
    assert poles[1] / poles[0] > 10
    res = step_steer(OVERSTEER)
    assert res["response_time_r"] == pytest.approx(res["response_time_r_first_order"],
                                                   rel=0.10)
    g = ct.tf(lateral_plant(OVERSTEER, ISO7401_SPEED)["r", "delta"])
    (n1, n0), (d1, d0) = g.num[0][0][-2:], g.den[0][0][-2:]
    assert res["tau_r"] == pytest.approx(d1 / d0 - n1 / n0, rel=1e-9)  # -G'(0)/G(0)
    chapter = step_steer(CAR)
    assert abs(chapter["response_time_r"] / chapter["response_time_r_first_order"] - 1) > 0.05


def test_step_steer_without_a_steady_state_is_a_failed_test():
    wet = CAR.replace(tire=Tire("fiala", mu=0.3))
    res = step_steer(wet)
    assert not res.completed and res.passed is False
    assert "no steady state" in res.reason and "limit" in res.reason
    above = step_steer(OVERSTEER, 30.0)
    assert not above.completed and "critical speed" in above.reason


@pytest.mark.parametrize("kw, name", [({"a_y": 0.0}, "a_y"), ({"a_y": 200.0}, "a_y"),
                                      ({"rise_time": 0.3}, "rise_time"),
                                      ({"duration": -1.0}, "duration"),
                                      ({"v_x": 0.0}, "v_x")])
def test_step_steer_refuses_bad_arguments_by_name(kw, name):
    with pytest.raises(OperatingPointError, match=name) as info:
        step_steer(CAR, **kw)
    assert info.value.argument == name


def test_results_print_short():
    res = step_steer(CAR)
    assert repr(res) == "<ProvingGroundResult iso7401-step of 'chapter': no verdict>"
    n = res.response.time.size
    assert repr(res.curves[1]) == f"<Curve response: 'r / steady state', {n} points>"
    assert res.to_dict()["metrics"]["tb_factor"] == res["tb_factor"]


def test_run_test_names_the_tests():
    with pytest.raises(OptionError, match="test must be one of 'iso7401-step', .*'iso4138'"):
        run_test("iso9999", CAR)


# -- ISO 7401 frequency response -----------------------------------------------------------------
@pytest.mark.parametrize("preset", ["chapter", "oversteer-demo"])
def test_sine_sweep_agrees_with_the_closed_form(preset):
    """The simulated sweep's gain and phase within 1 % and 1 degree of ct.frequency_response
    over 0.1-3 Hz (measured: 3.3e-4 and 0.016 deg on the chapter car, 5.7e-4 and 0.05 deg
    on the oversteer demo car, the piecewise-linear sine's sinc^2(pi/100))."""
    res = frequency_response(Vehicle.from_preset(preset))
    assert res["sweep_gain_error"] < 0.01
    assert math.degrees(res["sweep_phase_error"]) < 1.0
    sweep = [c for c in res.curves if c.label == "r sweep" and c.panel == "gain"][0]
    assert sweep.x[0] == 0.1 and sweep.x[-1] == 3.0 and sweep.y.size == 9


def test_frequency_response_metrics_from_the_transfer_function():
    """Resonance, peak ratio, 1 Hz phase lag and -3 dB bandwidth of r against the yaw-rate
    transfer function's polynomials evaluated with numpy (a dense grid and brentq)."""
    res = frequency_response(CAR)
    g = ct.tf(lateral_plant(CAR, ISO7401_SPEED)["r", "delta"])
    num, den = g.num[0][0], g.den[0][0]

    def h(f):
        s = 2j * np.pi * np.asarray(f)
        return np.polyval(num, s) / np.polyval(den, s) / (num[-1] / den[-1])

    f = np.linspace(0.01, 5.0, 200001)
    k = int(np.argmax(np.abs(h(f))))
    assert res["resonance_frequency_r"] == pytest.approx(f[k], abs=5e-5)
    assert res["peak_ratio_r"] == pytest.approx(abs(h(f[k])), rel=1e-8)
    assert res["phase_lag_r_1hz"] == pytest.approx(-np.angle(h(1.0)), rel=1e-9)
    bw = brentq(lambda x: abs(h(x)) - 2**-0.5, f[k], 5.0, xtol=1e-12)
    assert res["bandwidth_r"] == pytest.approx(bw, rel=1e-8)
    # the a_y gain of the chapter car only falls: no resonance
    assert math.isnan(res["resonance_frequency_a_y"]) and res["peak_ratio_a_y"] == 1.0


def test_frequency_response_without_a_steady_state_is_a_failed_test():
    res = frequency_response(CAR.replace(tire=Tire("fiala", mu=0.3)))
    assert not res.completed and "beyond the limit" in res.reason
    assert "critical speed" in frequency_response(OVERSTEER, 30.0).reason


@pytest.mark.parametrize("kw, name", [({"frequencies": [0.5, 20.0]}, "frequencies"),
                                      ({"frequencies": []}, "frequencies"),
                                      ({"points_per_period": 4}, "points_per_period"),
                                      ({"a_y": -1.0}, "a_y")])
def test_frequency_response_refuses_bad_arguments_by_name(kw, name):
    with pytest.raises(OperatingPointError, match=name):
        frequency_response(CAR, **kw)


# -- ISO 4138 steady-state circular driving ---------------------------------------------------
@pytest.mark.parametrize("preset", ["chapter", "oversteer-demo", "bmw-5-series"])
def test_circle_gradient_of_the_linear_tire_is_k_l(preset):
    """d delta / d a_y on the 100 m circle equals K l of eq. (1.31) to 0.1 % (measured:
    to rounding, the linear steady state is a straight line in a_y at constant radius)."""
    car = Vehicle.from_preset(preset)
    res = steady_state_circle(car)
    assert res["understeer_gradient"] == pytest.approx(car.stability_factor * car.wheelbase,
                                                       rel=1e-3)
    assert res["a_y_held"] == pytest.approx(4.9) and res["a_y_limit"] == math.inf
    assert res.passed is None and "a_y_max" in res.notes[0]


def test_circle_gradient_of_a_saturating_tire_is_the_handling_diagram():
    """On a Fiala tire (mu 0.9) the stepped circle's gradient (central differences of the
    steady steer) is the handling diagram's d(delta - l kappa)/d a_y (from the tire slopes)
    within 1 % up to 0.9 of the limit a_y (measured 0.2 %), and the steps end at the limit."""
    car = CAR.replace(tire=Tire("fiala", mu=0.9))
    res = steady_state_circle(car)
    curve = [c for c in res.curves if c.panel == "gradient"][0]
    low = curve.x < 0.9 * res["a_y_limit"]
    diagram = handling_diagram(car, 20.0, a_y=curve.x[low])
    np.testing.assert_allclose(np.radians(curve.y[low]), diagram.understeer_gradient,
                               rtol=0.01)
    assert res["understeer_gradient"] == pytest.approx(diagram.understeer_gradient[1],
                                                       rel=1e-3)
    assert res["a_y_limit"] == pytest.approx(0.9 * 9.81) and res["a_y_held"] == 8.8
    assert "limit" in res.notes[0]


def test_circle_ends_at_the_critical_speed_of_the_linear_oversteer_car():
    """On a 20 m circle the linear oversteer car reaches its critical speed (27.39 m/s) at
    a_y = v_c^2 / R = 37.5 m/s^2: the last step held is below it; on a 400 m circle that
    leaves fewer than 3 steps: a failed test with its reason."""
    res = steady_state_circle(OVERSTEER, radius=20.0, a_y_max=40.0)
    v_c = math.sqrt(-1 / OVERSTEER.stability_factor)
    assert res["a_y_held"] == pytest.approx(37.4) and res["a_y_held"] < v_c**2 / 20.0
    assert "critical speed" in res.notes[0]
    few = steady_state_circle(OVERSTEER, radius=400.0, a_y_step=1.0)
    assert not few.completed and "critical speed" in few.reason


def test_circle_of_an_oversteer_car_ends_where_its_steady_state_turns_unstable():
    res = steady_state_circle(OVERSTEER.replace(tire=Tire("fiala", mu=0.9)))
    assert res["understeer_gradient"] < 0 and res["a_y_held"] < 0.6 * res["a_y_limit"]
    assert "unstable" in res.notes[0] and "fold" in res.notes[0]


@pytest.mark.parametrize("kw, name", [({"radius": 0.0}, "radius"),
                                      ({"a_y_step": 2.0}, "a_y_step"),
                                      ({"a_y_max": math.inf}, "a_y_max")])
def test_circle_refuses_bad_arguments_by_name(kw, name):
    with pytest.raises(OperatingPointError, match=name):
        steady_state_circle(CAR, **kw)


# -- FMVSS 126 sine with dwell ------------------------------------------------------------------
#: 49 CFR 571.126 S5.2.1, S5.2.2, S5.2.3 (GB/T 30677-2014 5.1.2-5.1.4 states the same): the
#: yaw-rate ratios' limits and the smallest lateral displacement of a vehicle of 3500 kg or
#: less [m].
CFR_LIMITS = {"yaw_ratio_1s": 0.35, "yaw_ratio_1_75s": 0.20, "lateral_displacement": 1.83}
FIALA = CAR.replace(tire=Tire("fiala", mu=0.9))
BOS, COS = 0.5, 0.5 + 1 / 0.7 + 0.5  # beginning and end of steer [s]


def test_sine_with_dwell_of_the_linear_car_against_dop853():
    """The 5 A run's criteria against DOP853 at 1e-12 (tests/reference.py) on the same
    steer; the steer is the regulation's (0.7 Hz, the second peak held 500 ms), BOS where
    it reaches 5 deg of hand wheel (S7.11.6), the displacement the double integral of a_y
    from BOS (S7.11.9): here of a_y = dv_y/dt + v_x r, whose first integral is
    v_y + v_x psi, by Simpson's rule on a grid 8 times finer."""
    from scipy.integrate import simpson

    res = sine_with_dwell(CAR, multiples=[5.0])
    t, delta = res.response.time, res.response.inputs["delta"][0]
    amp = 5.0 * res["steer_0_3g"]
    dwell = (t >= BOS + 0.75 / 0.7) & (t <= BOS + 0.75 / 0.7 + 0.5)
    np.testing.assert_allclose(delta[dwell], -amp, rtol=1e-12)
    assert np.all(delta[t >= COS] == 0.0) and np.all(delta[t <= BOS] == 0.0)
    bos = brentq(lambda s: np.interp(s, t, delta) - math.radians(5.0) / 16, BOS, BOS + 0.1)
    assert bos - BOS == pytest.approx(math.asin(math.radians(5.0) / 16 / amp) / (2 * math.pi
                                                                            * 0.7), rel=1e-3)
    # each output step cut in 8 (uniform within it, so the steer's kinks stay the only ones)
    grid = np.append((t[:-1, None] + np.diff(t)[:, None] * np.arange(8) / 8).ravel(), t[-1])
    fine = grid[(grid >= bos - 1e-12) & (grid <= bos + 1.07 + 1e-12)]
    assert fine[0] == pytest.approx(bos, abs=1e-12) and fine.size > 1500
    ref = piecewise_dop853(CAR.params, grid, np.full(grid.size, ISO7401_SPEED),
                           np.interp(grid, t, delta), np.zeros(5))
    r = np.interp(t, grid, ref[1])
    second = (t > BOS + 0.5 / 0.7) & (t < COS)
    peak = r[second].min()
    assert res["yaw_ratio_1s"] == pytest.approx(np.interp(COS + 1.0, t, r) / peak, abs=1e-6)
    assert res["yaw_ratio_1_75s"] == pytest.approx(np.interp(COS + 1.75, t, r) / peak,
                                                   abs=1e-6)
    lateral_velocity = np.interp(fine, grid, ref[0] + ISO7401_SPEED * ref[4])
    shift = simpson(lateral_velocity - lateral_velocity[0], x=fine)
    assert res["lateral_displacement"] == pytest.approx(shift, abs=1e-6)
    # the offset from the straight path differs at third order in psi (here 3.1 cm)
    offset = np.interp(fine[-1], grid, ref[3]) - np.interp(bos, grid, ref[3])
    assert 0.02 < shift - offset < 0.05
    assert {v.clause: v.limit for v in res.verdicts} == {
        "S5.2.1": CFR_LIMITS["yaw_ratio_1s"], "S5.2.2": CFR_LIMITS["yaw_ratio_1_75s"],
        "S5.2.3": CFR_LIMITS["lateral_displacement"]}
    assert res.passed


def test_sine_with_dwell_on_the_saturating_plant_against_solve_ivp():
    """Each run's yaw-rate ratios and displacement on the Fiala plant (the default dop853
    engine) against solve_ivp (engine 'scipy', DOP853 at 1e-12) to 1e-4 (measured 9e-10),
    and A to 1e-9."""
    car = OVERSTEER.replace(tire=Tire("fiala", mu=0.9))
    # a short slow steer and a coarse sine (both engines run the same steer): A is not the point
    fast = {"multiples": [5.0], "steer_rate": 0.1, "points": 20}
    ours = sine_with_dwell(car, **fast)
    ivp = sine_with_dwell(car, **fast, engine="scipy")
    for a, b in zip(ours.curves, ivp.curves, strict=True):
        if a.panel == "ratios":
            assert np.all(np.abs(a.y) > 0.05)  # a yaw rate left to compare (0.22 and 0.13)
            np.testing.assert_allclose(a.y, b.y, atol=1e-4)
    assert ours["lateral_displacement"] == pytest.approx(ivp["lateral_displacement"], abs=1e-4)
    # S7.6.1's A, the regression on the slow steer, on both engines (measured 1e-13)
    assert ours["steer_0_3g"] == pytest.approx(ivp["steer_0_3g"], rel=1e-9)


def test_slowly_increasing_steer_leads_the_steady_state_by_the_chapter_lag():
    """S7.6's A exceeds the steady steer of 0.3 g by the ramp's lead, rate x tau_a
    (eq. 1.47): on the linear car A less that lead is the steady steer to 1e-4 at the
    regulation's rate; on a Fiala tire (mu 0.9) at a 20 times slower steer it is the
    nonlinear steady state's to 0.5 % (measured 0.34 %; A alone 0.81 %, 11.7 % at the
    regulation's rate)."""
    res = sine_with_dwell(CAR, multiples=[1.5])
    steady = 0.3 * 9.81 / float(ct.dcgain(lateral_plant(CAR, ISO7401_SPEED)["a_y", "delta"]))
    assert res["steer_0_3g_steady"] == pytest.approx(steady, rel=1e-12)
    assert res["steer_0_3g_qss"] == pytest.approx(steady, rel=1e-4)
    assert res["steer_0_3g"] / steady - 1 > 0.09  # the lag, at 13.5 deg/s of hand wheel
    slow = sine_with_dwell(FIALA, steer_rate=math.radians(13.5 / 16) / 20, multiples=[1.5])
    target = float(nonlinear_steady_state(FIALA, ISO7401_SPEED, a_y=0.3 * 9.81).delta)
    assert slow["steer_0_3g_qss"] == pytest.approx(target, rel=5e-3)


def ramp_a_closed_form(car, rate, duration, dt=0.01):
    """S7.6.1's A of the small-slip plant from its ramp response in partial fractions
    (no simulation): a_y = rate (D t + sum r_i (e^(p_i t) - 1 - p_i t) / p_i^2), the
    line of steer against a_y fitted on the rising samples between 0.1 g and 0.375 g."""
    from scipy.signal import residue, ss2tf

    plant = lateral_plant(car, ISO7401_SPEED)["a_y", "delta"]
    num, den = ss2tf(plant.A, plant.B, plant.C, plant.D)
    res, poles, direct = residue(num[0], den)
    t = np.arange(0.0, duration, dt)
    pt = poles[:, None] * t
    a_y = rate * (direct[0] * t + np.sum(res[:, None] * (np.exp(pt) - 1 - pt)
                                         / poles[:, None] ** 2, axis=0)).real
    band = (a_y >= 0.1 * 9.81) & (a_y <= 0.375 * 9.81)
    slope, intercept = np.polyfit(a_y[band], rate * t[band], 1)
    return slope * 0.3 * 9.81 + intercept


def test_slowly_increasing_steer_that_is_not_quasi_steady():
    """The oversteer demo at 80 km/h (0.81 of its critical speed): its slowest mode decays
    in 1.03 s, longer than the ramp takes to 0.1 g, so the first-order lead rate x tau_a
    does not hold (it would give a negative steer): steer_0_3g_qss is nan and a note says
    why. A is the regression on the closed-form ramp response (partial fractions) to
    1e-6, three times the steady steer; amplitudes from that A move the car past 1.83 m
    at 5 A, from the steady A (a_from='steady') it fails S5.2.3 (1.31 m)."""
    rate = math.radians(13.5) / 16
    ramp = sine_with_dwell(OVERSTEER, multiples=[5.0])
    assert math.isnan(ramp["steer_0_3g_qss"])
    assert any("not quasi-steady" in n for n in ramp.notes)
    assert ramp["steer_0_3g"] == pytest.approx(ramp_a_closed_form(OVERSTEER, rate, 3.0),
                                               rel=1e-6)
    steady = 0.3 * 9.81 / float(ct.dcgain(lateral_plant(OVERSTEER, ISO7401_SPEED)["a_y",
                                                                                 "delta"]))
    assert ramp["steer_0_3g_steady"] == pytest.approx(steady, rel=1e-12)
    assert ramp["steer_0_3g"] / steady > 2.5
    assert ramp.conditions["A"] == ramp["steer_0_3g"] and ramp.passed
    low = sine_with_dwell(OVERSTEER, multiples=[5.0], a_from="steady")
    assert low.conditions["A"] == pytest.approx(steady, rel=1e-12)
    assert {v.clause: v.passed for v in low.verdicts} == {"S5.2.1": True, "S5.2.2": True,
                                                          "S5.2.3": False}
    assert 1.0 < low["lateral_displacement"] < CFR_LIMITS["lateral_displacement"]


def test_sine_with_dwell_amplitudes_end_at_300_deg():
    """S7.7.2-S7.7.4: from 1.5 A in steps of 0.5 A to the larger of 6.5 A and 270 deg of
    hand wheel, or to 300 deg when 6.5 A is more, no run above the last; the last run
    held to 300 deg stands for the runs of 5 A or more (S5.2). At a ratio of 50 the
    chapter car's A is 73 deg: 1.5 A ... 4 A, then 300 deg."""
    res = sine_with_dwell(CAR, steering_ratio=50)
    a_hw = math.degrees(res.conditions["A"]) * 50
    hand = np.degrees(np.max(np.abs(res.response.inputs["delta"]), axis=1)) * 50
    assert 6.5 * a_hw > 300 and 5 * a_hw > 300
    want = [*np.arange(1.5, 300 / a_hw, 0.5) * a_hw, 300.0]
    np.testing.assert_allclose(hand, want, rtol=1e-9)
    assert [v.clause for v in res.verdicts] == ["S5.2.1", "S5.2.2", "S5.2.3"]
    assert res.verdicts[2].where == f"{300 / a_hw:.3g} A"
    lin = sine_with_dwell(CAR)  # ratio 16: 6.5 A is 162 deg, the series goes on to 270
    hand = np.degrees(np.max(np.abs(lin.response.inputs["delta"]), axis=1)) * 16
    assert hand[-1] == pytest.approx(270.0, rel=1e-12) and np.all(np.diff(hand) > 0)
    assert hand[-2] == pytest.approx(10.5 * math.degrees(lin.conditions["A"]) * 16, rel=1e-12)


def test_sine_with_dwell_verdicts_of_linear_and_saturating_cars(capsys):
    """The linear chapter car passes all three criteria; on a Fiala tire (mu 0.9) it spins
    at the large amplitudes (the yaw rate does not decay: S5.2.1 and S5.2.2 fail) and still
    moves more than 1.83 m (S5.2.3 passes): the CLI says so and exits 3."""
    lin = sine_with_dwell(CAR)
    assert lin.passed and len(lin.verdicts) == 3 and lin["runs"] == 20
    code, out, _ = cli(capsys, "test", "fmvss126", "--tire", "fiala", "--mu", "0.9",
                       "--format", "json")
    sat = json.loads(out)["tests"][0]
    assert code == 3 and sat["passed"] is False
    failed = {v["clause"] for v in sat["verdicts"] if not v["passed"]}
    assert failed == {"S5.2.1", "S5.2.2"}
    assert sat["metrics"]["lateral_displacement"] > CFR_LIMITS["lateral_displacement"]
    assert sat["metrics"]["yaw_ratio_1s"] > 0.99  # the yaw rate of the spin does not decay


def test_sine_with_dwell_without_0_3_g_is_a_failed_test():
    res = sine_with_dwell(CAR.replace(tire=Tire("fiala", mu=0.25)))
    assert not res.completed and res.passed is False and "0.3 g" in res.reason


@pytest.mark.parametrize("kw, name", [({"steering_ratio": 0.0}, "steering_ratio"),
                                      ({"multiples": []}, "multiples"),
                                      ({"points": 5}, "points"),
                                      ({"steer_rate": 3.0}, "steer_rate")])
def test_sine_with_dwell_refuses_bad_arguments_by_name(kw, name):
    with pytest.raises(OperatingPointError, match=name):
        sine_with_dwell(CAR, **kw)


# -- the CLI: lazyveh-ctrl test NAME -------------------------------------------------------------
def cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_test_all_json_is_the_library(capsys):
    code, out, err = cli(capsys, "test", "all", "--format", "json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert [t["test"] for t in data["tests"]] == ["iso7401-step", "iso7401-sine", "iso4138",
                                                  "fmvss126"]
    step = data["tests"][0]
    assert step["metrics"]["response_time_r"] == pytest.approx(step_steer(CAR)["response_time_r"])
    assert step["units"]["response_time_r"] == "s" and step["passed"] is None
    fmvss = data["tests"][3]
    assert fmvss["passed"] is True and {v["clause"] for v in fmvss["verdicts"]} == {
        "S5.2.1", "S5.2.2", "S5.2.3"}
    assert data["passed"] is True
    assert data["skipped"] == {"iso3888-2": "the vehicle has no width, front_overhang, "
                                            "rear_overhang (keys of the [vehicle] table)"}


def test_cli_test_exit_3_when_the_test_cannot_run(capsys):
    """A missing steady state is a failed test with its reason (the exit 3 of a completed
    test that fails is in the FMVSS 126 verdicts' test above)."""
    code, out, _ = cli(capsys, "test", "iso7401-step", "--tire", "fiala", "--mu", "0.5",
                       "--ay", "9")
    assert code == 3 and "not completed: no steady state" in out


def test_cli_test_table_in_degrees_and_csv_of_the_run(capsys, tmp_path):
    path = tmp_path / "step.csv"
    code, out, _ = cli(capsys, "test", "iso7401-step", "--vx", "20", "--csv", str(path))
    res = step_steer(CAR, 20.0)
    assert code == 0 and "result: no verdict" in out
    line = [x for x in out.splitlines() if x.strip().startswith("sideslip")][0]
    assert float(line.split()[1]) == pytest.approx(math.degrees(res["sideslip"]), rel=1e-5)
    assert "deg" in line
    header, *rows = path.read_text().splitlines()
    assert header == "time [s],delta [rad],r [rad/s],a_y [m/s^2],beta [rad],Y [m]"
    data = np.array([[float(x) for x in row.split(",")] for row in rows])
    np.testing.assert_array_equal(data[:, 2], res.response.outputs["r"])


def test_cli_test_plot(capsys, tmp_path):
    path = tmp_path / "circle.png"
    code, _, _ = cli(capsys, "test", "iso4138", "--plot", str(path))
    assert code == 0 and path.read_bytes()[:4] == b"\x89PNG"
    panels = steady_state_circle(CAR).plot()
    assert panels.axes.shape == (2, 1) and len(panels.artists["steer"]) == 1


@pytest.mark.parametrize("argv, words", [
    (["iso4138", "--radius", "0"], "--radius must be finite and > 0 m, got 0.0"),
    (["iso7401-step", "--ay", "200"], "--ay must be finite, > 0 m/s^2 and at most 98.1"),
    (["fmvss126", "--steering-ratio", "-1"], "--steering-ratio must be finite and > 0"),
    (["iso7401-step", "--radius", "50"], "iso7401-step takes no radius"),
    (["iso4138", "--a-from", "steady"], "iso4138 takes no a_from"),
    (["fmvss126", "--path", "best"], "fmvss126 takes no path"),
    (["fmvss126", "--a-from", "measured"], "invalid choice: 'measured'"),
    (["all", "--csv", "-"], "'-' (stdout) takes one test"),
    (["iso9999"], "invalid choice"),
])
def test_cli_test_refuses_bad_input_in_one_line(capsys, argv, words):
    code, out, err = cli(capsys, "test", *argv)
    assert code == 2 and out == "" and words in err and err.count("\n") == 1


def test_cli_test_help_states_the_library_defaults(capsys):
    import inspect

    assert main(["test", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    sig = {name: inspect.signature(f).parameters for name, f in
           (("step", step_steer), ("circle", steady_state_circle), ("swd", sine_with_dwell))}
    assert sig["step"]["v_x"].default == sig["swd"]["v_x"].default == pytest.approx(80 / 3.6)
    assert f"80 km/h = {sig['step']['v_x'].default:g})" in text
    assert f"[m/s^2] (default: {sig['step']['a_y'].default:g})" in text
    assert f"[m] (default: {sig['circle']['radius'].default:g})" in text
    assert sig["swd"]["steering_ratio"].default is None  # the vehicle's, else the default
    assert f"fmvss126 without one: {DEFAULT_STEERING_RATIO:g}); iso4138, fmvss126" in text
    assert f"(default: {sig['swd']['a_from'].default}); fmvss126" in text
    path = inspect.signature(obstacle_avoidance).parameters["path"].default
    assert f"(default: {path}); iso3888-2" in text


# -- the vehicle's optional dimensions and the steering-wheel angles (issue 21 leftovers) -----
def test_vehicle_dimensions_from_toml_checked_like_the_other_fields(tmp_path):
    """steering_ratio, width and the overhangs are optional [vehicle] keys, None unless given,
    checked against DIMENSION_RANGES with the unit-slip hint; a test that needs one names it
    and its TOML key."""
    base = CAR.to_dict()
    table = "\n".join(f"{k} = {base[k]!r}" for k in ("mass", "a1", "a2", "yaw_inertia",
                                                    "cornering_stiffness_front",
                                                    "cornering_stiffness_rear"))
    path = tmp_path / "car.toml"
    path.write_text(f"[vehicle]\nname = 'mine'\n{table}\nsteering_ratio = 15.5\nwidth = 1.8\n"
                    "front_overhang = 0.9\nrear_overhang = 0\n")
    car = Vehicle.from_toml(path)
    assert (car.steering_ratio, car.width, car.front_overhang, car.rear_overhang) == (
        15.5, 1.8, 0.9, 0.0)
    assert Vehicle(**car.to_dict()) == car and CAR.width is None
    assert car.params.tolist() == CAR.params.tolist()  # the model's parameters unchanged
    path.write_text(f"[vehicle]\n{table}\nwidth = 1800\n")
    with pytest.raises(VehicleParameterError, match=r"car.toml: \[vehicle\] width must be "
                       r"between 0.5 and 4 m .*got 1800 m; looks like mm: did you mean 1.8 m"):
        Vehicle.from_toml(path)
    for kw, words in (({"rear_overhang": -0.1}, "rear_overhang must be finite and >= 0 m"),
                      ({"steering_ratio": 0.5}, "steering_ratio must be between 1 and 50 "),
                      ({"front_overhang": "0.9"}, "front_overhang must be a number in m")):
        with pytest.raises(VehicleParameterError, match=words):
            CAR.replace(**kw)
    with pytest.raises(VehicleParameterError) as info:
        CAR.require("front_overhang", "iso3888-2")
    assert str(info.value).count("\n") == 0
    assert "iso3888-2 needs the vehicle's front_overhang [m]" in str(info.value)
    assert "front_overhang = ... in the [vehicle] table" in str(info.value)


def test_circle_steering_wheel_gradient_in_degrees_per_g(capsys):
    """ISO 4138's steering-wheel gradient is i_s K l in deg/g (K l of eq. 1.31 to 0.1 %), from
    the vehicle's steering_ratio, the argument overriding it; none without a ratio."""
    car = CAR.replace(steering_ratio=16.0)
    res = steady_state_circle(car)
    k_l = CAR.stability_factor * CAR.wheelbase
    assert res["steering_wheel_gradient"] == pytest.approx(16.0 * k_l * 9.81 * 180 / math.pi,
                                                           rel=1e-3)
    assert res.metrics["steering_wheel_gradient"].unit == "deg/g"
    over = steady_state_circle(car, steering_ratio=12.0)
    assert over["steering_wheel_gradient"] / res["steering_wheel_gradient"] == pytest.approx(
        12.0 / 16.0, rel=1e-12) and over.conditions["steering_ratio"] == 12.0
    assert "steering_wheel_gradient" not in steady_state_circle(CAR).metrics
    code, out, _ = cli(capsys, "test", "iso4138", "--steering-ratio", "12")
    line = [x for x in out.splitlines() if x.strip().startswith("steering_wheel_gradient")][0]
    assert code == 0 and float(line.split()[1]) == pytest.approx(
        over["steering_wheel_gradient"], rel=1e-5) and line.split()[2] == "deg/g"
    with pytest.raises(OperatingPointError, match="steering_ratio must be finite and between 1 "
                       "and 50"):
        steady_state_circle(CAR, steering_ratio=80.0)


def test_sine_with_dwell_reads_the_vehicle_steering_ratio():
    """FMVSS 126's hand-wheel rate (13.5 deg/s) goes through the vehicle's steering_ratio;
    without one the default 16 is assumed and a note says so; A does not depend on it
    (the slow steer's lead rate x tau_a aside, eq. 1.47)."""
    own = sine_with_dwell(CAR.replace(steering_ratio=20.0), multiples=[1.5])
    assert own.conditions["steering_ratio"] == 20.0 and own.notes == ()
    assert own.conditions["steer_rate"] == pytest.approx(math.radians(13.5) / 20.0, rel=1e-15)
    default = sine_with_dwell(CAR, multiples=[1.5])
    assert default.conditions["steering_ratio"] == DEFAULT_STEERING_RATIO
    assert "steering_ratio (a key of the [vehicle] table)" in default.notes[0]
    assert own["steer_0_3g_qss"] == pytest.approx(default["steer_0_3g_qss"], rel=1e-4)


def test_the_sheet_section_of_the_report():
    """reproduce's "Standard tests" section: none for the chapter's reproduction; for a car,
    each test's metrics in a table, its criteria and result (a test that cannot run says
    why), in the Markdown page and the HTML page's contents."""
    from lazyveh_ctrl.report import render, studies

    assert studies.standard_tests(CAR, "chapter") == ()
    circle = steady_state_circle(CAR.replace(steering_ratio=16.0))
    wet = step_steer(CAR.replace(tire=Tire("fiala", mu=0.3)))
    md = "\n".join(render._sheet_markdown([circle, wet]))
    assert f"| steering_wheel_gradient | {circle['steering_wheel_gradient']:.4g} | deg/g |" in md
    assert "Result: failed, not completed: no steady state" in md
    assert "Result: measured (the standard sets no limit)." in md
    assert ("standard", "Standard tests") in render._sections([], (), [circle])
    assert render._sections([], (), ()) == [("numbers", "The chapter's numbers"),
                                            ("verdicts", "Verdicts")]


# -- ISO 3888-2 obstacle avoidance ------------------------------------------------------------
#: ISO 3888-2:2011 Table 1 (as we read it; Project Chrono's ISO 3888-2 track agrees): the
#: sections' lengths [m] and the coned ones' widths for a car of width W [m].
TABLE_1 = {"lengths": (12.0, 13.5, 11.0, 12.5, 12.0), "total": 61.0, "offset": 1.0,
           "widths": (lambda w: 1.1 * w + 0.25, lambda w: w + 1.0, lambda w: 3.0)}
SIZED = CAR.replace(width=1.8, front_overhang=0.9, rear_overhang=0.9)


@pytest.mark.parametrize("width", [1.6, 1.8, 2.1])
def test_iso3888_2_gates_are_the_standards_table(width):
    from lazyveh_ctrl.proving_ground import iso3888_2_gates, iso3888_2_road

    gates = iso3888_2_gates(width)
    ends = np.cumsum((0.0,) + TABLE_1["lengths"])
    assert ends[-1] == TABLE_1["total"]
    assert [(g[0], g[1]) for g in gates] == [(ends[0], ends[1]), (ends[2], ends[3]),
                                             (ends[4], ends[5])]
    w1, w3, w5 = (f(width) for f in TABLE_1["widths"])
    np.testing.assert_allclose([g[3] - g[2] for g in gates], [w1, w3, w5], rtol=1e-15)
    assert gates[1][2] - gates[0][3] == pytest.approx(TABLE_1["offset"], rel=1e-14)
    assert gates[2][2] == gates[0][2]  # section 5 on section 1's right edge
    # the path is G2 (clothoids) and leaves straight along section 5's centre line
    road = iso3888_2_road(width)
    assert np.max(np.abs(road.continuity().curvature_jump)) < 1e-12
    x, y = road.position(road.length)
    assert float(road.heading(road.length)) == pytest.approx(0.0, abs=1e-12)
    assert float(y) == pytest.approx((gates[2][2] + gates[2][3]) / 2, abs=1e-9)
    assert float(x) == pytest.approx(TABLE_1["total"] + 20.0, abs=1e-6)


def footprint_clearance(car, gates, response, n=1001):
    """Independent path: the footprint's outline sampled densely (complex rotation), the
    smallest distance of an outline point inside a gate's x-range to its edges."""
    out = response.outputs
    z = out["X"] + 1j * out["Y"]
    rot = np.exp(1j * out["psi"])
    f, r, h = car.a1 + car.front_overhang, -(car.a2 + car.rear_overhang), car.width / 2
    u = np.linspace(0.0, 1.0, n)
    outline = np.concatenate([f + 1j * h * (1 - 2 * u), r + 1j * h * (1 - 2 * u),
                              r + (f - r) * u + 1j * h, r + (f - r) * u - 1j * h])
    pts = z[:, None] + rot[:, None] * outline[None, :]
    best = math.inf
    for x0, x1, lo, hi in gates:
        inside = (pts.real >= x0) & (pts.real <= x1)
        margin = np.minimum(pts.imag - lo, hi - pts.imag)
        best = min(best, float(np.min(np.where(inside, margin, math.inf))))
    return best


def test_iso3888_2_chapter_car_passes_a_low_mu_oversteer_car_fails():
    """On the S-curves the chapter car (inverse + LQR, linear tire) passes at 12 m/s: its
    clearance is the densely sampled footprint's to 1 mm; the highest passing entry speed
    by bisection is a speed that passes, and the bisection's upper speed fails, on the
    steer-rate limit (the note says so). The oversteer car on a Fiala tire of mu 0.3
    fails at 80 km/h (it spins out of the track)."""
    from lazyveh_ctrl.proving_ground import iso3888_2_gates

    res = obstacle_avoidance(SIZED, 12.0, path="s-curves", speed_range=(10.0, 16.0),
                             tolerance=3.0)
    assert res.passed and 0 < res["clearance"] < 0.215  # inside gate 1's 0.215 m margin
    assert res["clearance"] == pytest.approx(
        footprint_clearance(SIZED, iso3888_2_gates(1.8), res.response), abs=1e-3)
    assert res["max_passing_speed"] == 13.0  # 10 passes, 16 fails, 13 passes
    assert math.isnan(res["path_use"]) and res.conditions["path"] == "s-curves"
    assert any(n.startswith("fails from 16 m/s: its steer is on the rate limit for")
               for n in res.notes)
    wet = OVERSTEER.replace(width=1.8, front_overhang=0.9, rear_overhang=0.9)
    spin = obstacle_avoidance(wet, plant=wet.replace(tire=Tire("fiala", mu=0.3)),
                              path="s-curves", find_max_speed=False)
    assert spin.passed is False and spin["clearance"] < -1.0
    assert [v.clause for v in spin.verdicts] == ["ISO 3888-2 4.1"]


def test_iso3888_2_needs_the_footprint_and_all_skips_it(capsys):
    with pytest.raises(VehicleParameterError, match="iso3888-2 needs the vehicle's width"):
        obstacle_avoidance(CAR)
    with pytest.raises(VehicleParameterError, match="rear_overhang = ... in the \\[vehicle\\]"):
        obstacle_avoidance(CAR.replace(width=1.8, front_overhang=0.9))
    code, out, err = cli(capsys, "test", "iso3888-2")
    assert code == 2 and out == "" and "width = ... in the [vehicle] table" in err
    assert err.count("\n") == 1


def test_iso3888_2_best_line_is_the_cars():
    """The best line (iso3888_2_best_road) at 20 m/s, where the S-curves fail from 16 m/s:
    a G2 road that leaves straight; the peak steer rate its linear programme predicts (the
    inverse law on eq. 1.14) is the simulated run's (follow_road's kernel, with the LQR)
    to 5 % (measured 2.5 %); the chapter car passes on it without reaching the steer-rate
    limit, its clearance the densely sampled footprint's to 1 mm and inside the design's
    5 cm margin."""
    from lazyveh_ctrl.proving_ground import (
        BEST_LINE_MARGIN,
        iso3888_2_best_road,
        iso3888_2_gates,
    )

    road, use = iso3888_2_best_road(SIZED, 20.0)
    assert np.max(np.abs(road.continuity().curvature_jump)) < 1e-12
    assert float(road.heading(road.length)) == pytest.approx(0.0, abs=1e-12)
    res = obstacle_avoidance(SIZED, 20.0, find_max_speed=False)
    assert res.conditions["path"] == "best" and res["path_use"] == use
    t, delta = res.response.time, res.response.outputs["delta"]
    peak_rate = np.max(np.abs(np.diff(delta) / np.diff(t)))
    assert peak_rate / math.radians(30.0) == pytest.approx(use, rel=0.05)
    assert use < 1 and res["time_at_steer_rate_limit"] == 0.0
    assert res.passed and 0 < res["clearance"] < BEST_LINE_MARGIN
    assert res["clearance"] == pytest.approx(
        footprint_clearance(SIZED, iso3888_2_gates(1.8), res.response), abs=1e-3)
    with pytest.raises(OperatingPointError, match="margin must be finite and between 0"):
        obstacle_avoidance(SIZED, 20.0, margin=0.5)
