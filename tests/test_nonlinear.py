"""The nonlinear plant, its steady state and the handling diagram; CommonRoad as a peer."""

import functools
import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import root

from lazyveh_ctrl import Vehicle, handling, lateral_plant, maneuvers, simulate, steady_state_gains
from lazyveh_ctrl.core import derived
from lazyveh_ctrl.core.model import GRAVITY
from lazyveh_ctrl.errors import (
    CriticalSpeedError,
    DivergenceError,
    ManeuverError,
    NoSteadyStateError,
    OperatingPointError,
    OptionError,
    VehicleParameterError,
)
from lazyveh_ctrl.maneuvers import Maneuver
from lazyveh_ctrl.nonlinear import (
    handling_diagram,
    nonlinear_path_model,
    nonlinear_rhs,
    nonlinear_steady_state,
    simulate_nonlinear,
)
from lazyveh_ctrl.tires import Tire

PRESETS = ["chapter", "bmw-5-series", "cadillac-srx", "oversteer-demo"]
PACEJKA = dict(C_front=1.3, E_front=-0.5, C_rear=1.45, E_rear=0.3)


def tire(model, mu=0.9, **kw):
    if model == "linear":
        return Tire(**kw)
    return Tire(model, mu=mu, **(dict(PACEJKA, **kw) if model == "pacejka" else kw))


def car_with(name, model, **kw):
    return Vehicle.from_preset(name).replace(tire=tire(model, **kw))


# -- the plant: its small-slip linearisation is the linear plant ----------------------------

@pytest.mark.parametrize("model", ["linear", "fiala", "pacejka"])
@pytest.mark.parametrize("name", PRESETS)
def test_linearisation_at_zero_slip_is_the_lateral_plant(name, model):
    car = car_with(name, model)
    sys = nonlinear_path_model(car)
    for v_x in (5.0, 20.0):
        # forward differences: eps small enough for the Fiala |tan a| tan a term (see docstring)
        lin = ct.linearize(sys, np.zeros(5), [v_x, 0.0], eps=1e-11)
        ref = lateral_plant(car, v_x)
        np.testing.assert_allclose(lin.A[:2, :2], ref.A, rtol=1e-9, atol=0)
        np.testing.assert_allclose(lin.B[:2, [1]], ref.B, rtol=1e-9, atol=0)
        rows = [sys.output_labels.index(n) for n in ref.output_labels]
        np.testing.assert_allclose(lin.C[np.ix_(rows, [0, 1])], ref.C, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(lin.D[rows, 1:2], ref.D, rtol=1e-9, atol=1e-12)
    assert sys.input_labels == ["v_x", "delta"]
    assert sys.state_labels == ["v_y", "r", "X", "Y", "psi"]
    assert sys.output_labels == ["v_y", "r", "X", "Y", "psi", "beta", "a_y", "kappa"]


def test_params_drive_the_system_and_are_all_required():
    car = car_with("chapter", "fiala", mu=0.9)
    sys = nonlinear_path_model(car)
    t = np.linspace(0.0, 1.5, 151)
    u = np.vstack([np.full_like(t, 20.0), np.minimum(t, 1.0) * 0.05])
    wet = ct.input_output_response(sys, t, u, np.zeros(5), params={"mu": 0.4},
                                   solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})
    ref = ct.input_output_response(nonlinear_path_model(car_with("chapter", "fiala", mu=0.4)),
                                   t, u, np.zeros(5), solve_ivp_kwargs={"rtol": 1e-10,
                                                                        "atol": 1e-12})
    np.testing.assert_allclose(wet.outputs, ref.outputs, rtol=1e-12, atol=1e-12)
    assert np.max(wet.outputs[sys.output_labels.index("a_y")]) <= 0.4 * GRAVITY * (1 + 1e-9)
    with pytest.raises(VehicleParameterError, match="missing"):
        sys.updfcn(0.0, np.zeros(5), [20.0, 0.0], {k: v for k, v in sys.params.items()
                                                   if k != "mu"})
    pac = nonlinear_path_model(car_with("chapter", "pacejka", cg_height=0.5))
    assert pac.input_labels == ["v_x", "delta", "a_x"]
    assert set(pac.params) >= {"mu", "C_front", "E_front", "C_rear", "E_rear", "cg_height"}


def test_linearisation_at_a_cornering_steady_state():
    """NonlinearSteadyState.A, B (analytic, the local tire slopes) against ct.linearize."""
    car = car_with("chapter", "pacejka")
    ss = nonlinear_steady_state(car, 18.0, a_y=0.8 * 0.9 * GRAVITY)
    sys = nonlinear_path_model(car)
    lin = ct.linearize(sys, [ss.v_y, ss.r, 0, 0, 0], [18.0, ss.delta], eps=1e-7)
    np.testing.assert_allclose(lin.A[:2, :2], ss.A, rtol=1e-5)
    np.testing.assert_allclose(lin.B[:2, 1], ss.B, rtol=1e-5)
    # the operating point is an equilibrium of the lateral states
    rhs = nonlinear_rhs("pacejka", car.params, car.tire.law_params(), [ss.v_y, ss.r, 0, 0, 0],
                        18.0, ss.delta)
    np.testing.assert_allclose(rhs[:2], 0.0, atol=1e-12)


# -- simulation engines -----------------------------------------------------------------------

@pytest.mark.parametrize("recipe", ["chapter_steer_ramp", "chapter_speed_ramp"])
def test_linear_tire_equals_the_fast_engine(chapter_car, recipe):
    man = getattr(maneuvers, recipe)(chapter_car)
    fast = simulate(chapter_car, man, engine="fast")
    ours = simulate_nonlinear(chapter_car, man)
    for name in ("v_y", "r", "a_y", "beta", "kappa", "X", "Y", "psi"):
        scale = np.max(np.abs(fast.outputs[name]))
        np.testing.assert_allclose(ours.outputs[name], fast.outputs[name], rtol=0,
                                   atol=1e-8 * scale, err_msg=name)
    np.testing.assert_array_equal(ours.time, fast.time)


def test_scipy_and_control_engines_agree_on_a_saturating_plant():
    car = car_with("bmw-5-series", "fiala", mu=0.8)
    man = Maneuver([0.0, 1.0, 3.0], [22.0, 22.0, 22.0], [0.0, 0.06, 0.06])
    a = simulate_nonlinear(car, man, engine="scipy")
    b = simulate_nonlinear(car, man, engine="control")
    assert a.outputs["a_y"].max() > 0.9 * 0.8 * GRAVITY  # well into the nonlinear range
    for name in ("v_y", "r", "a_y", "X", "Y"):
        scale = np.max(np.abs(a.outputs[name]))
        np.testing.assert_allclose(b.outputs[name], a.outputs[name], atol=1e-9 * scale,
                                   err_msg=name)
    assert a.output_labels == ["v_y", "r", "X", "Y", "psi", "beta", "a_y", "kappa"]


def test_a_batch_of_maneuvers_is_the_single_runs():
    """One stacked solve_ivp for a batch: each trace as its own run, and exact scaling."""
    car = car_with("cadillac-srx", "pacejka", mu=0.9)
    ramps = [Maneuver([0.0, 1.0, 2.5], [18.0, 18.0, 22.0], [0.0, d, d], name=f"{d}")
             for d in (0.01, 0.03)]
    ramps.append(Maneuver([0.0, 0.5, 2.5], [15.0, 15.0, 15.0], [0.02, 0.04, 0.04]))
    batch = simulate_nonlinear(car, ramps, outputs=["r", "a_y"])
    assert batch.outputs["r"].shape == (3, batch.time.size)
    assert batch.trace_labels == ["cadillac-srx: 0.01", "cadillac-srx: 0.03",
                                  "cadillac-srx: maneuver"]
    for i, man in enumerate(ramps):
        one = simulate_nonlinear(car, man, timepts=batch.time, outputs=["r", "a_y"])
        for name in ("r", "a_y"):
            scale = np.max(np.abs(one.outputs[name]))
            np.testing.assert_allclose(batch.outputs[name][i], one.outputs[name], rtol=0,
                                       atol=1e-9 * scale, err_msg=f"{i} {name}")
    # the linear law, inputs that differ only in scale: one step sequence, exactly scaled
    linear = Vehicle.from_preset("cadillac-srx")
    scaled = simulate_nonlinear(linear, ramps[:2], outputs=["v_y", "r"],
                                solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-9})
    for name in ("v_y", "r"):
        np.testing.assert_allclose(scaled.outputs[name][1], 3 * scaled.outputs[name][0],
                                   rtol=1e-12, atol=1e-15)
    with pytest.raises(TypeError, match="a Maneuver or a non-empty list"):
        simulate_nonlinear(car, [])


def test_load_transfer_input_from_the_speed_history():
    car = car_with("chapter", "fiala", mu=0.9, cg_height=0.55)
    braking = Maneuver([0.0, 4.0], [25.0, 15.0], [0.01, 0.01])
    res = simulate_nonlinear(car, braking, outputs=["a_y", "r"])
    np.testing.assert_allclose(res.inputs[2], -2.5, rtol=1e-12)
    assert res.input_labels == ["v_x", "delta", "a_x"] and res.output_labels == ["a_y", "r"]
    # the same run without a CG height loads the axles statically: a different car
    static = simulate_nonlinear(car_with("chapter", "fiala", mu=0.9), braking)
    assert np.max(np.abs(res.outputs["r"] - static.outputs["r"])) > 1e-3
    # at constant speed the CG height changes nothing
    steady = Maneuver([0.0, 1.0], [20.0, 20.0], [0.0, 0.05])
    np.testing.assert_allclose(simulate_nonlinear(car, steady).outputs,
                               simulate_nonlinear(car_with("chapter", "fiala", mu=0.9),
                                                  steady).outputs, rtol=0, atol=1e-14)


def test_divergence_and_bad_arguments():

    demo = Vehicle.from_preset("oversteer-demo")
    spin = Maneuver([0.0, 30.0], [40.0, 40.0], [0.001, 0.001], x0=[0, 0, 0, 0, 0])
    with pytest.raises(DivergenceError, match="passed 1000"):
        simulate_nonlinear(demo, spin, solve_ivp_kwargs={"rtol": 1e-6})
    with pytest.raises(OptionError, match="engine"):
        simulate_nonlinear(demo, spin, engine="fast")
    with pytest.raises(OptionError, match="outputs must be one of"):
        simulate_nonlinear(demo, spin, outputs=["yaw"])
    with pytest.raises(TypeError):
        simulate_nonlinear([demo], spin)


# -- steady state -------------------------------------------------------------------------------

@pytest.mark.parametrize("name", PRESETS)
def test_linear_tire_steady_state_is_the_closed_form(name):
    car = Vehicle.from_preset(name)
    delta = np.array([-0.03, -0.004, 0.0, 0.002, 0.02])
    for v_x in (3.0, 12.0, 25.0):
        gains = steady_state_gains(car, v_x)
        for ss in (nonlinear_steady_state(car, v_x, delta),
                   nonlinear_steady_state(car, v_x, a_y=gains[3] * delta)):
            for value, gain in zip((ss.v_y, ss.r, ss.beta, ss.a_y, ss.kappa), gains,
                                   strict=True):
                np.testing.assert_allclose(value, gain * delta, rtol=1e-10,
                                           atol=1e-10 * abs(gain) * 0.03)
            np.testing.assert_allclose(ss.delta, delta, rtol=1e-10, atol=1e-16)
            assert np.all(ss.stable)


@pytest.mark.parametrize("model", ["fiala", "pacejka"])
@pytest.mark.parametrize("name", ["chapter", "cadillac-srx", "oversteer-demo"])
def test_steady_state_solves_the_equations_of_motion(name, model):
    """Against an independent root solve of the right-hand side, from the linear guess."""
    car = car_with(name, model, mu=0.85)
    v_x = 15.0
    hd = handling_diagram(car, v_x)
    for frac in (0.2, 0.6, 0.97):
        delta = frac * hd.delta_max
        ss = nonlinear_steady_state(car, v_x, delta)
        gains = steady_state_gains(car, v_x)
        sol = root(lambda x, d=delta: nonlinear_rhs(model, car.params, car.tire.law_params(),
                                                    [x[0], x[1], 0, 0, 0], v_x, d)[:2],
                   [ss.v_y * (1 + 1e-3), ss.r * (1 - 1e-3)] if frac > 0.5 else
                   [gains[0] * delta, gains[1] * delta], tol=1e-13)
        assert np.max(np.abs(sol.fun)) < 1e-10
        np.testing.assert_allclose([ss.v_y, ss.r], sol.x, rtol=1e-9, atol=1e-12)
        assert ss.a_y == pytest.approx(ss.r * v_x, rel=1e-14)
        assert ss.stable


def test_steady_state_is_where_a_held_steer_settles():
    car = car_with("bmw-5-series", "pacejka", mu=0.9)
    ss = nonlinear_steady_state(car, 20.0, a_y=0.85 * 0.9 * GRAVITY)
    step = Maneuver([0.0, 0.5, 8.0], [20.0] * 3, [0.0, ss.delta, ss.delta])
    res = simulate_nonlinear(car, step, solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12,
                                                          "max_step": 0.05})
    assert res.outputs["r"][-1] == pytest.approx(ss.r, rel=1e-7)
    assert res.outputs["v_y"][-1] == pytest.approx(ss.v_y, rel=1e-6)
    assert res.outputs["a_y"][-1] == pytest.approx(ss.a_y, rel=1e-7)


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("mu", [0.3, 0.7, 1.1])
@pytest.mark.parametrize("model", ["fiala", "pacejka"])
def test_steady_state_limit_is_mu_g(name, mu, model):
    """Static loads, one friction coefficient: both axles saturate at mu F_z, a_y = mu g."""
    car = car_with(name, model, mu=mu)
    hd = handling_diagram(car, 20.0)
    assert hd.a_y_limit == pytest.approx(mu * GRAVITY, rel=5e-3)
    assert hd.limit_axle == "both"
    # second path: the wanted-a_y solve reaches it and refuses beyond it
    assert nonlinear_steady_state(car, 20.0, a_y=0.999 * mu * GRAVITY).a_y > 0
    with pytest.raises(NoSteadyStateError, match=r"v_x = 20 m/s .* beyond the limit"):
        nonlinear_steady_state(car, 20.0, a_y=1.001 * mu * GRAVITY)
    # third path, understeering cars: the steer solve up to the largest steer
    if handling(car).steer_behaviour == "understeer":
        top = nonlinear_steady_state(car, 20.0, hd.delta_max * (1 - 1e-9))
        assert top.a_y == pytest.approx(mu * GRAVITY, rel=5e-3)


def test_slow_steer_ramp_reaches_mu_g():
    """The transient path: a slow ramp past the limit steer tops out at mu g (never above)."""
    mu = 0.8
    car = car_with("chapter", "fiala", mu=mu)
    hd = handling_diagram(car, 20.0)
    ramp = Maneuver([0.0, 10.0], [20.0, 20.0], [0.0, 1.5 * hd.delta_max])
    res = simulate_nonlinear(car, ramp, timepts=np.linspace(0.0, 10.0, 501),
                             solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-11, "max_step": 0.05})
    peak = res.outputs["a_y"].max()
    assert peak == pytest.approx(mu * GRAVITY, rel=5e-3)
    assert peak <= mu * GRAVITY * (1 + 1e-9)


def test_no_steady_state_and_critical_speed_errors():
    car = car_with("chapter", "fiala", mu=0.9)
    with pytest.raises(NoSteadyStateError) as info:
        nonlinear_steady_state(car, 20.0, 0.3)
    message = str(info.value)
    assert "delta = 0.3 rad at v_x = 20 m/s" in message and "8.829 m/s^2" in message
    demo = car_with("oversteer-demo", "fiala", mu=0.9)
    hd = handling_diagram(demo, 20.0)
    assert hd.a_y_at_delta_max < 0.7 * hd.a_y_limit  # the fold comes before the limit
    with pytest.raises(NoSteadyStateError, match="turns unstable"):
        nonlinear_steady_state(demo, 20.0, 1.01 * hd.delta_max)
    fold = nonlinear_steady_state(demo, 20.0, a_y=[0.9 * hd.a_y_at_delta_max,
                                                   1.1 * hd.a_y_at_delta_max])
    assert fold.stable.tolist() == [True, False]
    with pytest.raises(CriticalSpeedError, match="27.386"):
        nonlinear_steady_state(demo, 30.0, 0.001)
    assert not nonlinear_steady_state(demo, 30.0, a_y=1.0).stable  # exists, unstable
    for kwargs, pattern in [({}, "neither"), ({"delta": 0.01, "a_y": 1.0}, "both"),
                            ({"delta": math.nan}, "delta must be finite"),
                            ({"a_y": "1"}, "a_y must be a number"),
                            ({"delta": 0.01, "a_x": 1.0}, "needs load transfer")]:
        with pytest.raises(OperatingPointError, match=pattern):
            nonlinear_steady_state(car, 20.0, **kwargs)
    with pytest.raises(OperatingPointError, match="v_x"):
        nonlinear_steady_state(car, -1.0, 0.01)


@pytest.mark.parametrize("name", ["chapter", "oversteer-demo"])
def test_steady_state_over_an_array_of_speeds_is_the_scalar_one(name):
    """Quasi-steady states along a maneuver: one call over (v_x, delta) pairs."""
    car = car_with(name, "fiala", mu=0.8)
    v_x = np.linspace(6.0, 22.0, 9)
    delta = 0.5 * min(handling_diagram(car, v).delta_max for v in v_x)
    arr = nonlinear_steady_state(car, v_x[:, None], [[delta, -0.3 * delta]])
    assert arr.a_y.shape == arr.r.shape == (9, 2) and arr.v_x.shape == (9, 2)
    for i, v in enumerate(v_x):
        one = nonlinear_steady_state(car, v, [delta, -0.3 * delta])
        for field in ("v_y", "r", "a_y", "delta"):
            np.testing.assert_allclose(getattr(arr, field)[i], getattr(one, field),
                                       rtol=1e-13, atol=1e-15, err_msg=field)
        np.testing.assert_allclose(arr.A[i], one.A, rtol=1e-13)
    wanted = nonlinear_steady_state(car, v_x, a_y=2.0)
    np.testing.assert_allclose(wanted.r, 2.0 / v_x, rtol=1e-14)
    top = [handling_diagram(car, v).delta_max for v in (8.0, 20.0)]
    with pytest.raises(NoSteadyStateError, match=r"at v_x = 20 m/s is beyond the limit"):
        nonlinear_steady_state(car, [8.0, 20.0], 1.01 * top[1])
    with pytest.raises(OperatingPointError, match="must broadcast"):
        nonlinear_steady_state(car, [10.0, 20.0], [0.01, 0.02, 0.03])


@settings(max_examples=25)
@given(delta=st.floats(0.0, 0.05), v_x=st.floats(5.0, 35.0))
def test_steady_state_is_odd_in_steer(delta, v_x):
    car = car_with("cadillac-srx", "pacejka", mu=1.0)
    try:
        left = nonlinear_steady_state(car, v_x, delta)
    except NoSteadyStateError:
        return
    right = nonlinear_steady_state(car, v_x, -delta)
    assert right.r == -left.r and right.v_y == -left.v_y and right.a_y == -left.a_y


# -- the handling diagram -------------------------------------------------------------------

@pytest.mark.parametrize("model", ["linear", "fiala", "pacejka"])
@pytest.mark.parametrize("name", PRESETS)
def test_understeer_gradient_is_k_l_at_small_a_y(name, model):
    car = car_with(name, model)
    hd = handling_diagram(car, 12.0)
    k_l = car.stability_factor * car.wheelbase                         # eq. (1.31) times l
    k_derived = float(derived.stability_factor(*car.params)) * car.wheelbase
    assert hd.understeer_gradient[0] == pytest.approx(k_l, rel=1e-12)
    assert hd.understeer_gradient[0] == pytest.approx(k_derived, rel=1e-12)
    expected = "understeer" if k_l > 0 else "oversteer"
    assert hd.limit_behaviour == expected
    if model == "linear":
        assert hd.limit_behaviour == handling(car).steer_behaviour
        assert math.isinf(hd.a_y_limit) and hd.limit_axle == "none"
        np.testing.assert_allclose(hd.delta_minus_l_kappa, k_l * hd.a_y, rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize("model", ["fiala", "pacejka"])
def test_understeer_gradient_is_the_slope_of_the_diagram(model):
    """The analytic gradient (tire slopes) against finite differences of delta - l kappa."""
    car = car_with("chapter", model, mu=0.9)
    a_y = np.linspace(0.0, 0.95 * 0.9 * GRAVITY, 4001)
    hd = handling_diagram(car, 20.0, a_y=a_y)
    fd = np.gradient(hd.delta_minus_l_kappa, a_y, edge_order=2)
    np.testing.assert_allclose(hd.understeer_gradient[1:-1], fd[1:-1], rtol=2e-4)
    ell = car.wheelbase
    np.testing.assert_allclose(hd.delta, ell * a_y / 20.0**2 + hd.delta_minus_l_kappa,
                               rtol=1e-12, atol=1e-16)
    # delta - l kappa does not depend on the speed; delta does
    other = handling_diagram(car, 31.0, a_y=a_y)
    np.testing.assert_array_equal(other.delta_minus_l_kappa, hd.delta_minus_l_kappa)
    assert np.all(other.delta[1:] < hd.delta[1:])
    # odd in a_y
    mirror = handling_diagram(car, 20.0, a_y=-a_y)
    np.testing.assert_array_equal(mirror.delta, -hd.delta)


def test_load_transfer_decides_which_axle_saturates_first():
    car = car_with("chapter", "fiala", mu=0.9, cg_height=0.55)
    static = handling_diagram(car, 20.0)
    assert static.limit_axle == "both" and static.limit_behaviour == "understeer"
    braking = handling_diagram(car, 20.0, a_x=-3.0)          # load to the front
    assert braking.limit_axle == "rear" and braking.limit_behaviour == "oversteer"
    accelerating = handling_diagram(car, 20.0, a_x=3.0)      # load to the rear
    assert accelerating.limit_axle == "front" and accelerating.limit_behaviour == "understeer"
    a1, a2 = car.a1, car.a2
    # the limit of the rear: mu F_z2 l / (m a1) with F_z2 = m (g a1 + a_x h) / l
    assert braking.a_y_limit == pytest.approx(0.9 * (GRAVITY * a1 - 3.0 * 0.55) / a1,
                                              rel=1e-12)
    assert accelerating.a_y_limit == pytest.approx(0.9 * (GRAVITY * a2 - 3.0 * 0.55) / a2,
                                                   rel=1e-12)
    assert braking.a_y_limit < static.a_y_limit and accelerating.a_y_limit < static.a_y_limit
    data = braking.to_dict()
    assert data["limit_behaviour"] == "oversteer" and data["units"]["a_y"] == "m/s^2"
    assert len(data["a_y"]) == len(data["understeer_gradient"]) == 101


def test_handling_diagram_json_and_errors():
    import json

    linear = handling_diagram(Vehicle.from_preset("chapter"), 20.0, n=5)
    data = json.loads(json.dumps(linear.to_dict()))
    assert data["a_y_limit"] is None and data["a_y"][-1] == pytest.approx(0.5 * GRAVITY)
    with pytest.raises(OperatingPointError, match="n must be an integer >= 2"):
        handling_diagram(Vehicle.from_preset("chapter"), 20.0, n=1)
    with pytest.raises(NoSteadyStateError):
        handling_diagram(car_with("chapter", "fiala", mu=0.5), 20.0, a_y=[1.0, 5.0])


def test_numeric_paths_import_neither_sympy_nor_control(fresh_python):
    code = (
        "import sys\n"
        "from lazyveh_ctrl import Vehicle\n"
        "from lazyveh_ctrl.tires import Tire\n"
        "from lazyveh_ctrl.nonlinear import handling_diagram, nonlinear_steady_state\n"
        "car = Vehicle.from_preset('chapter').replace(tire=Tire('pacejka', mu=0.9, "
        "C_front=1.3, E_front=0.0, C_rear=1.3, E_rear=0.0))\n"
        "handling_diagram(car, 20.0); nonlinear_steady_state(car, 20.0, 0.02)\n"
        "assert 'sympy' not in sys.modules, 'a numeric path imported sympy'\n"
        "assert 'control' not in sys.modules, 'the steady state imported python-control'\n"
    )
    proc = fresh_python.run(code)
    assert proc.returncode == 0, proc.stderr


# -- CommonRoad's single-track drift model as an external peer ----------------------------------
#
# commonroad-vehicle-models (vehiclemodels) 3.x, vehicle_dynamics_std: states
# x = (sx, sy, delta, v, psi, r, beta, omega_f, omega_r) with v the speed of the mass
# centre and beta its side-slip, so v_x = v cos(beta), v_y = v sin(beta); inputs
# (steering rate, longitudinal acceleration). Its tires are Pacejka's Magic Formula per
# axle with the axle load F_z (the parameter set's p_dy1 = mu at zero camber, p_cy1 = C,
# p_ey1 = E, K_y = p_ky1 F_z, so C_alpha_i = -p_ky1 F_zi and CommonRoad's B < 0 is our
# force-against-slip sign); the shifts S_Hy, S_Vy vanish at zero camber. The mapping:
# a, b -> a1, a2; m, I_z -> mass, yaw_inertia; h_s -> cg_height. Unlike ours it has exact
# atan slip angles, the front force resolved through cos(delta), wheel spin with
# longitudinal slip and combined slip, and it loads the axles with its acceleration
# input. As the chapter assumes the force that keeps the speed is supplied (after
# eq. 1.14), its dv/dt is held at 0: the speed is held by a force along the velocity.

@functools.cache  # its YAML files are read and parsed at each call; nothing changes them
def _commonroad(vehicle_id):
    import importlib

    module = importlib.import_module(f"vehiclemodels.parameters_vehicle{vehicle_id}")
    p = getattr(module, f"parameters_vehicle{vehicle_id}")()
    t = p.tire
    ell = p.a + p.b
    loads = np.array([p.m * GRAVITY * p.b / ell, p.m * GRAVITY * p.a / ell])
    car = Vehicle(p.m, p.a, p.b, p.I_z, -t.p_ky1 * loads[0], -t.p_ky1 * loads[1],
                  name=f"commonroad-vehicle{vehicle_id}",
                  source="commonroad-vehicle-models, parameters_vehicle"
                         f"{vehicle_id}.yaml and parameters_tire.yaml",
                  tire=Tire("pacejka", mu=t.p_dy1, C_front=t.p_cy1, E_front=t.p_ey1,
                            C_rear=t.p_cy1, E_rear=t.p_ey1, cg_height=p.h_s))
    return p, car


def _cr_rhs(p, x, steer_rate, u=0.0):
    from vehiclemodels.vehicle_dynamics_std import vehicle_dynamics_std

    f = vehicle_dynamics_std(list(x), [steer_rate, u], p)
    f[3] = 0.0  # constant speed (see above)
    return f


def _cr_ramp(p, v0, rate, t_ramp, t_end, timepts):
    from scipy.integrate import solve_ivp
    from vehiclemodels.init_std import init_std

    x = init_std([0.0, 0.0, 0.0, v0, 0.0, 0.0, 0.0], p)
    parts = []
    for t0, t1, rho in ((0.0, t_ramp, rate), (t_ramp, t_end, 0.0)):
        keep = (timepts >= t0) & (timepts <= t1)
        sol = solve_ivp(lambda t, y, r=rho: _cr_rhs(p, y, r), (t0, t1), x, method="LSODA",
                        t_eval=timepts[keep], rtol=1e-10, atol=1e-12)
        parts.append(sol.y if t0 == 0.0 else sol.y[:, 1:])
        x = sol.y[:, -1]
    return np.concatenate(parts, axis=1)


def _cr_branch(p, v0, u=0.0):
    """CommonRoad's steady states at v0 and acceleration input u, by a_y = v r continuation.

    Unknowns beta, delta, omega_f, omega_r with d(beta)/dt = dr/dt = d(omega)/dt = 0; the
    step halves where the solve fails, so the last row is the limit (to 1e-6 m/s^2).
    """
    scale = p.I_y_w / (p.m * GRAVITY * p.R_w)
    omega = v0 / p.R_w
    guess, rows, a_c, step = [0.0, 0.0, omega, omega], [], 0.0, 0.5
    while step > 1e-6:
        target = a_c + step

        def residual(z, a=target):
            beta, delta, w_f, w_r = z
            f = _cr_rhs(p, [0, 0, delta, v0, 0, a / v0, beta, w_f, w_r], 0.0, u)
            return [f[6], f[5], f[7] * scale, f[8] * scale]

        sol = root(residual, guess, method="hybr", options={"xtol": 1e-13})
        if sol.success and np.max(np.abs(sol.fun)) < 1e-9:
            a_c, guess = target, sol.x
            rows.append((target, *sol.x))
        else:
            step /= 2
    rows = np.array(rows)
    beta, delta = rows[:, 1], rows[:, 2]
    r = rows[:, 0] / v0
    v_x = v0 * np.cos(beta)
    return {"a_y": r * v_x, "delta": delta, "beta": beta, "r": r,   # a_y = r v_x, eq. (1.20)
            "delta_minus_l_kappa": delta - (p.a + p.b) * r / v_x}


@pytest.mark.parametrize("vehicle_id", [1, 2, 3])
def test_commonroad_agrees_at_small_slip_over_a_steer_ramp(vehicle_id):
    """A 0.01 rad/s ramp to 0.02 rad at 20 m/s (a_y ~ 3 m/s^2), then held.

    Reached (vehicles 1, 2, 3): r within 0.24 %, 0.09 %, 0.09 % of its peak, v_y within
    0.64 %, 0.70 %, 1.1 %. The gap is CommonRoad's free-rolling wheels: its tire's
    S_Hx shift leaves them at a longitudinal slip of -0.1 to -0.15 %, whose
    kappa-induced side force (r_Vy5, r_Vy6) turns the car a little even at delta = 0.
    Less CommonRoad's own zero-steer run, both agree to 0.13 % (v_y) and 0.05 % (r).
    """
    p, car = _commonroad(vehicle_id)
    v0, timepts = 20.0, np.linspace(0.0, 4.0, 401)
    cr = _cr_ramp(p, v0, 0.01, 2.0, 4.0, timepts)
    np.testing.assert_allclose(cr[2], np.minimum(timepts, 2.0) * 0.01, atol=1e-9)
    drift = _cr_ramp(p, v0, 0.0, 2.0, 4.0, timepts)
    ramp = Maneuver([0.0, 2.0, 4.0], [v0] * 3, [0.0, 0.02, 0.02], x0=np.zeros(5))
    ours = simulate_nonlinear(car, ramp, timepts=timepts)
    for name, peer, zero, tolerance in (
            ("v_y", cr[3] * np.sin(cr[6]), drift[3] * np.sin(drift[6]), 1.5e-2),
            ("r", cr[5], drift[5], 3e-3)):
        scale = np.max(np.abs(peer))
        err = np.max(np.abs(ours.outputs[name] - peer)) / scale
        assert err < tolerance, (name, err)
        err = np.max(np.abs(ours.outputs[name] - (peer - zero))) / scale
        assert err < 2e-3, (name, "less the zero-steer drift", err)
        assert np.max(np.abs(zero)) > 0.2 * np.max(np.abs(ours.outputs[name] - peer))


def test_commonroad_limit_and_handling_diagram_agree():
    """Near the limit (BMW 320i, vehicle 2, 20 m/s).

    Reached: the limit a_y within 1.6 % (CommonRoad lower), delta(a_y) within 0.56 % up
    to 0.9 of the limit. Both cars are neutral at small slip (one tire set for both
    axles, stiffness proportional to load, so K = 0); CommonRoad ends in slight limit
    understeer. The limit gap is the front force resolved through cos(delta) in
    CommonRoad's yaw balance, a1 F_y1 cos(delta) = a2 F_y2: the front reaches its peak
    when the rear carries cos(delta) of its own, and the forces act on the velocity
    through cos(delta - beta) and cos(beta); at CommonRoad's limit steer and slip this
    projection accounts for the gap to 0.11 %. The chapter's small-steer form (1.4)-(1.5)
    drops these cosines.
    """
    p, car = _commonroad(2)
    v0 = 20.0
    cr = _cr_branch(p, v0)
    hd = handling_diagram(car, v0)
    assert car.stability_factor == pytest.approx(0.0, abs=1e-12)
    assert hd.limit_behaviour == "neutral"
    limit_cr = cr["a_y"].max()
    assert 0.98 < limit_cr / hd.a_y_limit < 1.0
    beta, delta = cr["beta"][-1], cr["delta"][-1]
    ell = p.a + p.b
    projection = (p.b * np.cos(delta - beta) + p.a * np.cos(delta) * np.cos(beta)) / ell
    assert limit_cr == pytest.approx(hd.a_y_limit * projection * np.cos(beta), rel=1.5e-3)
    below = cr["a_y"] < 0.9 * hd.a_y_limit
    ours = nonlinear_steady_state(car, v0, a_y=cr["a_y"][below])
    np.testing.assert_allclose(ours.delta, cr["delta"][below], rtol=8e-3)
    # the diagram's shape: flat (neutral) for both, CommonRoad bending to understeer
    assert np.all(np.abs(cr["delta_minus_l_kappa"][below]) < 0.01 * cr["delta"][below].max())
    assert cr["delta_minus_l_kappa"][-1] > 0


@pytest.mark.parametrize(("u", "behaviour", "tolerance"),
                         [(2.0, "understeer", 1e-2), (-2.0, "oversteer", 3.5e-2)])
def test_commonroad_load_transfer_shapes_the_diagram_alike(u, behaviour, tolerance):
    """Quasi-steady at a_x = u (CommonRoad's acceleration input u, speed held).

    Both load the axles by u h_s: power understeer when driving, brake oversteer when
    braking, with the same limit axle. Reached: the limits within 0.8 % (+2 m/s^2) and
    3.2 % (-2 m/s^2). CommonRoad's rear drive torque (or its 66/34 brake split) puts
    the wheels at a longitudinal slip of a few per cent, whose combined-slip loss and
    kappa-induced side force our model, without wheel spin, does not have; at small a_y
    they dominate CommonRoad's delta - l kappa, so the shape is compared by sign.
    """
    p, car = _commonroad(2)
    v0 = 20.0
    cr = _cr_branch(p, v0, u)
    hd = handling_diagram(car, v0, a_x=u)
    assert hd.limit_behaviour == behaviour
    assert hd.limit_axle == ("front" if behaviour == "understeer" else "rear")
    assert cr["a_y"].max() == pytest.approx(hd.a_y_limit, rel=tolerance)
    sign = 1.0 if behaviour == "understeer" else -1.0
    beyond = cr["a_y"] >= 1.0
    assert np.all(sign * cr["delta_minus_l_kappa"][beyond] > 0)
    assert np.all(sign * hd.delta_minus_l_kappa[1:] > 0)
    assert np.all(np.diff(sign * cr["delta_minus_l_kappa"][beyond]) > 0)


# -- issue 18: the handling diagram at and above the critical speed; each point's stability --

def test_the_critical_speed_at_the_edge_handling_diagram_delta_max_is_finite():
    """Issue 18: at, one float step below and above v_c the diagram gave delta_max = nan."""
    demo = car_with("oversteer-demo", "fiala", mu=0.9)
    v_c = handling(demo).critical_speed                      # small-slip, static loads
    for v in (v_c, np.nextafter(v_c, 0.0), np.nextafter(v_c, np.inf), 30.0):
        hd = handling_diagram(demo, float(v), n=5)
        # documented: 0 at a_y = 0, the fold, where the steady state is already unstable
        assert hd.delta_max == 0.0 and hd.a_y_at_delta_max == 0.0
        assert not hd.stable.any()
        assert hd.to_dict()["delta_max"] == 0.0
        with pytest.raises(CriticalSpeedError):              # no steer has a steady state
            nonlinear_steady_state(demo, float(v), 1e-4)
    # and it is the limit from below: the fold's steer tends to 0 as v_x -> v_c
    near = handling_diagram(demo, v_c * (1 - 1e-6), n=2)
    assert 0.0 < near.delta_max < 1e-12 and 0.0 < near.a_y_at_delta_max < 1e-4
    linear = handling_diagram(Vehicle.from_preset("oversteer-demo"), v_c, n=2)
    assert linear.delta_max == 0.0
    assert math.isinf(handling_diagram(Vehicle.from_preset("oversteer-demo"), 20.0,
                                       n=2).delta_max)


def test_handling_diagram_all_unstable_marks_each_points_stability(capsys):
    """Issue 18: handling-diagram --preset oversteer-demo --tire fiala --mu 0.9 --vx 30
    printed 101 steady states, all unstable, with no stability column or warning."""
    import json

    from lazyveh_ctrl.cli import main

    demo = car_with("oversteer-demo", "fiala", mu=0.9)
    sys = nonlinear_path_model(demo)
    for v, stable in ((30.0, [False] * 3), (20.0, [True, True, False])):
        hd = handling_diagram(demo, v, a_y=[0.0, 3.0, 7.0])
        assert hd.stable.tolist() == stable
        assert np.all(hd.stable == (hd.eigenvalues.real.max(axis=-1) < 0))
        ss = nonlinear_steady_state(demo, v, a_y=hd.a_y)
        for k in range(3):   # an independent path: python-control's Jacobian of the model
            x0 = [ss.v_y[k], ss.r[k], 0.0, 0.0, 0.0]
            lin = ct.linearize(sys, x0, [v, float(hd.delta[k])], eps=1e-7)
            np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(lin.A[:2, :2])),
                                       np.sort_complex(hd.eigenvalues[k]), rtol=1e-5)
    argv = ["handling-diagram", "--preset", "oversteer-demo", "--tire", "fiala", "--mu",
            "0.9", "--vx", "30"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "stable steady states: none of 101" in out and "every one is unstable" in out
    rows = out.splitlines()[4:]
    assert "stable" in out.splitlines()[3] and len(rows) == 11
    assert all(row.split()[-1] == "no" and float(row.split()[-2]) > 0 for row in rows)
    assert main([*argv, "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["stable"] == [False] * 101 and data["units"]["eigenvalues_real"] == "1/s"
    assert min(max(pair) for pair in data["eigenvalues_real"]) > 0
    # the plot crosses out the unstable points, on both panels, and counts them
    res = handling_diagram(demo, 20.0, n=11).plot()
    marks = res.artists["unstable"]
    assert len(marks) == 2 and marks[0].get_label() == "unstable steady state (4 of 11)"
    np.testing.assert_array_equal(marks[0].get_xdata(),
                                  handling_diagram(demo, 20.0, n=11).a_y[7:])
    assert handling_diagram(car_with("chapter", "fiala", mu=0.9), 20.0, n=5).plot(
        ).artists["unstable"] == []
    import matplotlib.pyplot as plt

    plt.close("all")


def test_api_errors_that_escape_the_hierarchy_handling_diagram_points():
    """n = 10**9 points ran out of memory (killed); a_y = [] gave an empty diagram."""
    from lazyveh_ctrl.errors import ResultSizeError

    car = car_with("chapter", "fiala", mu=0.9)
    with pytest.raises(ResultSizeError, match=r"would hold 298 GiB \(1,000,000,000 points.*"
                                              r"give n at most 3,355,443 points"):
        handling_diagram(car, 20.0, n=10**9)
    with pytest.raises(OperatingPointError, match=r"a_y must be 1-D with at least one value"):
        handling_diagram(car, 20.0, a_y=[])


# -- issue 19 item 1: the saturating plant on a fast fixed-step engine ---------------------
@pytest.mark.parametrize("model", ["fiala", "pacejka"])
def test_rk4_engine_against_dop853_on_the_chapter_ramp_and_a_rear_axle_limit(model):
    """engine='rk4' (the package's RK4 on Python floats) within 1e-6 m of DOP853 at 1e-12.

    The peer is the 'scipy' engine (solve_ivp DOP853, rtol 1e-12, atol 1e-13, restarted at
    every input kink, the array tire law of core.derived): the chapter's steer ramp and a
    limit steer step whose rear axle passes its peak slip, as one batch on a 1.5 s grid.
    """
    from lazyveh_ctrl.tires import axle_peak_slips

    car = car_with("chapter", model, mu=0.9, **(PACEJKA if model == "pacejka" else {}))
    limit = Maneuver([0.0, 0.3, 1.5], [20.0, 20.0, 20.0], [0.0, 0.15, 0.15], name="limit")
    t = np.linspace(0.0, 1.5, 151)
    mans = [maneuvers.chapter_steer_ramp(car), limit]
    fast = simulate_nonlinear(car, mans, timepts=t, engine="rk4")
    ref = simulate_nonlinear(car, mans, timepts=t, engine="scipy")
    rear_slip = np.abs(ref.states[0] - car.a2 * ref.states[1]) / 20.0
    assert np.max(rear_slip[1]) > axle_peak_slips(model, car.params,
                                                  **car.tire.law_params())[1]
    pos = np.hypot(fast.states[2] - ref.states[2], fast.states[3] - ref.states[3])
    assert np.max(pos) < 1e-6
    np.testing.assert_allclose(fast.states[:2], ref.states[:2], rtol=0, atol=1e-6)
    np.testing.assert_allclose(fast.outputs, ref.outputs, rtol=0, atol=1e-5)
    assert fast.title == f"simulate_nonlinear (rk4, {model} tire)"


@pytest.mark.parametrize("engine", ["rk4", "dop853"])
def test_rk4_engine_load_transfer_and_divergence(engine):
    """With load transfer the axle loads follow a_x per interval; a diverging run is refused."""
    from lazyveh_ctrl.errors import DivergenceError

    car = car_with("chapter", "fiala", mu=0.9, cg_height=0.5)
    brake = Maneuver([0.0, 0.1, 0.4, 0.6], [20.0, 20.0, 17.0, 17.0], [0.0, 0.05, 0.05, 0.05])
    t = np.linspace(0.0, 0.6, 61)
    fast = simulate_nonlinear(car, brake, timepts=t, engine=engine)
    ref = simulate_nonlinear(car, brake, timepts=t, engine="scipy")
    np.testing.assert_array_equal(fast.inputs, ref.inputs)
    np.testing.assert_allclose(fast.states, ref.states, rtol=0,
                               atol=1e-6 if engine == "rk4" else 1e-9)
    # the linear law on an oversteer car far above its critical speed grows without bound
    demo = car_with("oversteer-demo", "linear")
    fast_run = Maneuver([0.0, 10.0], [60.0, 60.0], [0.0, 0.0], x0=[0.1, 0.1, 0, 0, 0])
    with pytest.raises(DivergenceError, match=r"passed 1000 .* at t = .*critical speed") as got:
        simulate_nonlinear(demo, fast_run, engine=engine)
    with pytest.raises(DivergenceError) as exact:  # solve_ivp's terminal event: the crossing
        simulate_nonlinear(demo, fast_run, engine="scipy")
    # named at the first sample past the bound (rk4), or at the end of the step that passed
    # it, within one step after the crossing (dop853)
    assert 0 <= got.value.time - exact.value.time <= (0.01 if engine == "rk4" else 0.05)
    assert max(abs(q) for q in got.value.states) > 1e3


def test_rk4_engine_is_the_default_where_the_run_is_not_stiff():
    """simulation.default_engine: 'dop853' for a saturating car, 'scipy' (LSODA) on a stiff
    run."""
    from lazyveh_ctrl.simulation import default_engine
    from lazyveh_ctrl.vehicle import PARAMETER_RANGES

    car = car_with("chapter", "fiala", mu=0.9)
    ramp = Maneuver([0.0, 0.2, 0.4], [20.0, 20.0, 20.0], [0.0, 0.02, 0.02])
    assert default_engine(car, ramp) == "dop853" and default_engine(car) == "scipy"
    assert default_engine(Vehicle.from_preset("chapter"), ramp) == "fast"
    low = {f: PARAMETER_RANGES[f][0] for f in ("mass", "a1", "a2", "yaw_inertia")}
    high = {f: PARAMETER_RANGES[f][1] for f in ("cornering_stiffness_front",
                                                 "cornering_stiffness_rear")}
    tiny = Vehicle(**low, **high).replace(tire=Tire("fiala", mu=0.9))
    assert default_engine(tiny, ramp) == "scipy"
    resp = simulate(car, ramp)
    assert resp.title == "simulate (dop853, fiala tire)"
    np.testing.assert_array_equal(
        resp.states, simulate_nonlinear(car, ramp, engine="dop853").states)
    assert simulate_nonlinear(car, ramp).title == "simulate_nonlinear (dop853, fiala tire)"


@pytest.mark.parametrize("model", ["fiala", "pacejka"])
def test_dop853_engine_against_solve_ivp_on_the_chapter_ramp_and_a_spin(model, monkeypatch):
    """engine='dop853' (core.embedded.dop853 on floats, the folded tire law, the samples from
    its interpolant) within 2e-8 m of solve_ivp's DOP853 at rtol 1e-12 (the 'scipy' engine,
    the generated array law): the chapter's steer ramp over its kink at 2.7 s, and a limit
    steer whose rear axle passes three times its peak slip and spins the car (measured
    4e-9 m Fiala, 3e-10 m Pacejka; the RK4 engine is 2e-7 and 5e-7 m there)."""
    from lazyveh_ctrl.tires import axle_peak_slips

    car = car_with("chapter", model, mu=0.9, **(PACEJKA if model == "pacejka" else {}))
    spin = Maneuver([0.0, 0.3, 3.0], [20.0, 20.0, 20.0], [0.0, 0.15, 0.15], name="spin")
    t = np.linspace(0.0, 3.0, 301)
    mans = [maneuvers.chapter_steer_ramp(car), spin]
    fast = simulate_nonlinear(car, mans, timepts=t, engine="dop853")
    ref = simulate_nonlinear(car, mans, timepts=t, engine="scipy")
    rear_slip = np.abs(ref.states[0] - car.a2 * ref.states[1]) / 20.0
    peak = axle_peak_slips(model, car.params, **car.tire.law_params())[1]
    assert np.max(rear_slip[1]) > 2.5 * peak and np.max(np.abs(ref.states[4, 1])) > 1.5
    pos = np.hypot(fast.states[2] - ref.states[2], fast.states[3] - ref.states[3])
    assert np.max(pos) < 2e-8
    np.testing.assert_allclose(fast.states[:2], ref.states[:2], rtol=0, atol=1e-7)
    np.testing.assert_allclose(fast.outputs, ref.outputs, rtol=0, atol=1e-7)
    assert fast.title == f"simulate_nonlinear (dop853, {model} tire)"
    alone = simulate_nonlinear(car, spin, timepts=t, engine="dop853")
    np.testing.assert_array_equal(fast.states[:, 1], alone.states)  # the batch's trace alone
    # a long run goes in parts of _DOP853_PART samples, each restarted from the last state
    from lazyveh_ctrl import nonlinear

    monkeypatch.setattr(nonlinear, "_DOP853_PART", 37)
    parts = simulate_nonlinear(car, mans, timepts=t, engine="dop853")
    assert np.max(np.hypot(parts.states[2] - ref.states[2],
                           parts.states[3] - ref.states[3])) < 2e-8
    assert not np.array_equal(parts.states, fast.states)


def test_dop853_engine_runs_a_slow_ramp_that_once_left_a_sliver_step():
    """The ``'dop853'`` default on a 142.6 s ramp to 0.042 rad (Fiala, mu 0.9, 22.22 m/s).

    It raised ``RuntimeError: the step fell to 9e-14 s`` at 128.26 s: the
    inputs' kinks were found at every sample (rounding of a slow ramp), and
    a step ending a rounding short of its piece's end left a sliver. The
    ramp is slow, so the end state is near the quasi-steady turn at the last
    steer: the yaw rate within 1e-3, the sideslip speed, which lags more this
    close to the tire's limit, within 1e-2 (measured 4e-4 and 3.7e-3).
    """
    from lazyveh_ctrl.maneuvers import time_grid

    car = Vehicle.from_preset("chapter").replace(tire=Tire("fiala", mu=0.9))
    m = Maneuver([0.0, 142.6], [22.22, 22.22], [0.0, 0.042], name="slow-ramp")
    res = simulate_nonlinear(car, m, timepts=time_grid([m], 0.01), engine="dop853")
    ss = nonlinear_steady_state(car, 22.22, 0.042)
    end = res.states[:2, -1]
    assert np.all(np.isfinite(res.states))
    np.testing.assert_allclose(end[1], float(ss.r), rtol=1e-3)
    np.testing.assert_allclose(end[0], float(ss.v_y), rtol=1e-2)


def test_dop853_engine_that_gives_up_is_a_maneuver_error_naming_the_way_out(monkeypatch):
    """The step control giving up (max steps, a collapsed step) is one package error.

    A bare ``RuntimeError`` of ``core.embedded.dop853`` would reach the CLI as a
    traceback; the run's error names the engine and ``engine='scipy'``.
    """
    from lazyveh_ctrl.core import embedded

    def gives_up(*args, **kwargs):
        raise RuntimeError("dop853: the step fell to 9e-14 s at t = 1 s")

    monkeypatch.setattr(embedded, "dop853", gives_up)
    car = Vehicle.from_preset("chapter").replace(tire=Tire("fiala", mu=0.9))
    m = Maneuver([0.0, 1.0], [20.0, 20.0], [0.0, 0.01], name="short")
    with pytest.raises(ManeuverError, match=r"short.*the 'dop853' engine stopped: dop853: "
                                                r"the step fell .*engine='scipy'"):
        simulate_nonlinear(car, m, engine="dop853")
