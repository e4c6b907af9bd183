"""Lateral plant, steady-state gains and handling: three independent paths."""

import warnings

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lazyveh_ctrl import (
    LateralPlantFamily,
    Vehicle,
    handling,
    lag_times,
    lateral_plant,
    lateral_plant_lpv,
    steady_state_derivative,
    steady_state_gains,
)
from lazyveh_ctrl.core.conventions import PATH_OUTPUTS
from lazyveh_ctrl.core.model import state_matrices
from lazyveh_ctrl.errors import (
    CriticalSpeedError,
    NearCriticalSpeedWarning,
    OperatingPointError,
    VehicleParameterError,
)
from lazyveh_ctrl.plant import (
    CRITICAL_FRACTION,
    CRITICAL_MARGIN,
    SPEED_RANGE,
    critical_speed_on_locus,
    critical_speeds,
    params_array,
    path_model,
    steady_state_gains_batch,
    vehicle_params,
)

# Chapter (1.71)-(1.74): printed to two decimals.
CHAPTER_S_A_25 = 136.36
CHAPTER_S_A_20 = 104.35
CHAPTER_S_Y_10 = 2.94
CHAPTER_S_R_10 = 3.53


def _minus_a_inv_b(car, v):
    """Independent path: hand-written core matrices and numpy."""
    a, b = state_matrices(car.params, v)
    x = -np.linalg.solve(a, b)
    v_y, r = x
    a_y = (-(car.cornering_stiffness_front + car.cornering_stiffness_rear) * v_y / v
           + (-car.a1 * car.cornering_stiffness_front
              + car.a2 * car.cornering_stiffness_rear) * r / v
           + car.cornering_stiffness_front) / car.mass
    return np.array([v_y, r, v_y / v, a_y, r / v])


def test_chapter_printed_gains(chapter_car):
    s25 = steady_state_gains(chapter_car, 25.0)
    s20 = steady_state_gains(chapter_car, 20.0)
    s10 = steady_state_gains(chapter_car, 10.0)
    assert s25[3] == pytest.approx(CHAPTER_S_A_25, abs=0.005)
    assert s20[3] == pytest.approx(CHAPTER_S_A_20, abs=0.005)
    assert s10[0] == pytest.approx(CHAPTER_S_Y_10, abs=0.005)
    assert s10[1] == pytest.approx(CHAPTER_S_R_10, abs=0.005)


def test_three_paths_agree_random_vehicles(random_cars, rng):
    cars = random_cars(60) + [Vehicle.from_preset(n) for n in Vehicle.presets()]
    for car in cars:
        h = handling(car)
        top = min(60.0, CRITICAL_FRACTION * h.critical_speed)
        speeds = rng.uniform(0.5, top, 5)
        closed = steady_state_gains(car, speeds)
        for v, g in zip(speeds, closed, strict=True):
            dc = np.ravel(ct.dcgain(lateral_plant(car, v)))
            ref = _minus_a_inv_b(car, v)
            np.testing.assert_allclose(g, dc, rtol=1e-12, atol=1e-13 * np.abs(dc).max())
            np.testing.assert_allclose(g, ref, rtol=1e-12, atol=1e-13 * np.abs(ref).max())


def test_plant_matrices_match_core(random_cars):
    for car in random_cars(20):
        for v in (3.0, 17.0, 41.0):
            sys = lateral_plant(car, v)
            a, b = state_matrices(car.params, v)
            np.testing.assert_allclose(sys.A, a, rtol=1e-14)
            np.testing.assert_allclose(sys.B[:, 0], b, rtol=1e-14)


def test_named_signals(chapter_car):
    g = lateral_plant(chapter_car, 20.0)
    assert g.input_labels == ["delta"]
    assert g.state_labels == ["v_y", "r"]
    assert g.output_labels == ["v_y", "r", "beta", "a_y", "kappa"]
    sub = g["a_y", "delta"]
    assert float(ct.dcgain(sub)) == pytest.approx(steady_state_gains(chapter_car, 20.0)[3])


def test_vectorised_shape(chapter_car):
    v = np.linspace(1, 40, 12).reshape(3, 4)
    assert steady_state_gains(chapter_car, v).shape == (3, 4, 5)
    assert steady_state_gains(chapter_car, v, output="kappa").shape == (3, 4)
    with pytest.raises(ValueError, match="output"):
        steady_state_gains(chapter_car, 10.0, output="psi")


def test_family(chapter_car):
    fam = LateralPlantFamily(chapter_car, [5.0, 10.0, 20.0])
    assert len(fam) == 3 and fam[1].nstates == 2
    np.testing.assert_allclose(fam.dcgain(), steady_state_gains(chapter_car, fam.v_x),
                               rtol=1e-12)
    for p, sys in zip(fam.poles(), fam, strict=True):
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(sys.A)), p, rtol=1e-12)
    resp = fam.frequency_response(np.array([0.1, 1.0]), output="r")
    assert len(resp) == 3


@given(v=st.floats(0.5, 60), d=st.floats(-0.1, 0.1))
def test_linear_in_delta(v, d):
    car = Vehicle.from_preset("chapter")
    g = steady_state_gains(car, v)
    plant = lateral_plant(car, v)
    x = -np.linalg.solve(plant.A, plant.B[:, 0] * d)
    y = plant.C @ x + plant.D[:, 0] * d
    np.testing.assert_allclose(y, g * d, rtol=1e-10, atol=1e-14)


# Mirrored in delta, the car mirrors about its X axis: these change sign, the rest stay.
_ODD = ("v_y", "r", "Y", "psi", "beta", "a_y", "kappa", "y_0", "Y_0")


@settings(max_examples=12)
@given(v0=st.floats(5.0, 40.0), v1=st.floats(5.0, 40.0),
       steer=st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=3))
def test_a_run_at_minus_delta_is_the_mirror_image(v0, v1, steer):
    # the fast engine at a constant speed (its blocked scan) and along a ramp (its steps)
    from lazyveh_ctrl import Maneuver, simulate

    car = Vehicle.from_preset("chapter")
    time = [0.0, 0.7, 1.5, 3.0]
    speed = [v0, v0, v1, v1]
    delta = np.array([0.0, *steer])
    left = simulate(car, Maneuver(time, speed, delta))
    right = simulate(car, Maneuver(time, speed, -delta))
    straight = left.outputs["kappa"] == 0  # no ICR: +inf on both sides
    for name in PATH_OUTPUTS:
        a, b = left.outputs[name], right.outputs[name]
        mirror = np.where(straight, a, -a) if name in _ODD else a
        # exactly: IEEE rounding is symmetric, so every operation commutes with the sign
        np.testing.assert_array_equal(b, mirror, err_msg=name)


@given(v=st.floats(0.5, 80), scale=st.floats(0.5, 2.0))
def test_neutral_steer_gives_kinematic_yaw(v, scale):
    # a1 C1 = a2 C2 makes K = 0: S_r = v_x / l at every speed.
    car = Vehicle(1200.0, 1.2, 1.3, 1800.0, 65000.0 * scale, 65000.0 * scale * 1.2 / 1.3)
    h = handling(car)
    assert h.steer_behaviour == "neutral"
    assert steady_state_gains(car, v)[1] == pytest.approx(v / car.wheelbase, rel=1e-9)


def test_handling_chapter(chapter_car):
    h = handling(chapter_car)
    assert h.steer_behaviour == "understeer"
    assert h.stability_factor == pytest.approx(chapter_car.stability_factor, rel=1e-14)
    assert h.characteristic_speed == pytest.approx(np.sqrt(750.0), rel=1e-14)
    assert h.critical_speed == np.inf  # the one sentinel: no critical speed
    assert critical_speed_on_locus(chapter_car) == np.inf
    assert h.tangent_speed == pytest.approx(15.0, rel=1e-14)  # S_beta = 0 in (1.64)
    assert steady_state_gains(chapter_car, h.tangent_speed)[2] == pytest.approx(0, abs=1e-14)
    assert h.tangent_point(0.01) == pytest.approx(-chapter_car.a2, rel=1e-5)
    assert h.tangent_point(15.0) == pytest.approx(0.0, abs=1e-12)
    s = steady_state_gains(chapter_car, 20.0)
    exact = -np.sin(0.03 * s[2]) / (0.03 * s[4])  # eq. (1.78)
    assert h.tangent_point(20.0, 0.03) == pytest.approx(exact, rel=1e-14)


def test_critical_speed_locus_vs_closed_form(random_cars):
    demo = Vehicle.from_preset("oversteer-demo")
    cars = [demo] + [c.replace(a1=c.a2 * 1.4) for c in random_cars(20)]
    for car in cars:
        h = handling(car)
        assert h.steer_behaviour == "oversteer"
        assert h.critical_speed == pytest.approx(np.sqrt(-1 / car.stability_factor),
                                                 rel=1e-10)
        # the pole locus, an independent path to the same speed
        assert critical_speed_on_locus(car) == pytest.approx(h.critical_speed, rel=1e-10)
        # The plant exists above v_c and is unstable there.
        above = lateral_plant(car, 1.05 * h.critical_speed)
        assert np.max(above.poles().real) > 0
        below = lateral_plant(car, 0.95 * h.critical_speed)
        assert np.max(below.poles().real) < 0


def test_float_noise_is_not_oversteer():
    # K is zero up to rounding: a1 C1 == a2 C2 exactly but computed through floats.
    car = Vehicle(1000.0, 0.1 + 0.2, 0.3, 1500.0, 50000.0, 50000.0)
    assert handling(car).steer_behaviour == "neutral"


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, np.inf, -np.inf, [10.0, 0.0], 1e-320,
                                 1.3e154, 1e200, 9e-4, 1000.5])
def test_bad_speed(chapter_car, bad):
    pattern = r"v_x must be finite, between 0.001 and 1000 m/s, got"
    with pytest.raises(OperatingPointError, match=pattern):
        steady_state_gains(chapter_car, bad)
    with pytest.raises(OperatingPointError, match=pattern):
        lateral_plant(chapter_car, bad if np.ndim(bad) == 0 else 0.0)


@pytest.mark.parametrize("bad", ["20", b"20", True, np.array([True]), None, [20.0, "x"]])
def test_speed_must_be_a_number(chapter_car, bad):
    with pytest.raises(OperatingPointError, match="v_x must be a number"):
        steady_state_gains(chapter_car, bad)
    with pytest.raises(OperatingPointError, match="v_x must be a number"):
        lateral_plant(chapter_car, bad)


def test_speed_range_bounds_are_allowed(chapter_car):
    low, high = SPEED_RANGE
    assert np.all(np.isfinite(steady_state_gains(chapter_car, [low, high])))


def test_one_float_step_below_the_critical_speed_is_refused():
    """Within CRITICAL_MARGIN of v_c the gains would blow up: refused, never inf."""
    demo = Vehicle.from_preset("oversteer-demo")
    v_c = float(critical_speeds(demo.params))
    assert v_c == pytest.approx(np.sqrt(-1 / demo.stability_factor), rel=1e-15)
    for v in (np.nextafter(v_c, 0.0), v_c * (1 - 0.5 * CRITICAL_MARGIN)):
        with pytest.raises(CriticalSpeedError, match="by a relative 1e-08"):
            steady_state_gains(demo, v)
        with pytest.raises(CriticalSpeedError):
            steady_state_gains_batch(demo.params[None], [v])
    v = v_c * (1 - 2 * CRITICAL_MARGIN)
    with pytest.warns(NearCriticalSpeedWarning):
        gains = steady_state_gains(demo, v)
    # Finite and as accurate as the margin promises (1e-8 relative): against -A^-1 B.
    assert np.all(np.isfinite(gains))
    np.testing.assert_allclose(gains, _minus_a_inv_b(demo, v), rtol=1e-6)


def test_near_neutral_oversteer_critical_speed_beyond_1000_m_s():
    # K < 0 but tiny: the closed form gives about 1.7 km/s; the locus must find it too.
    car = Vehicle(1000.0, 1.25, 1.25, 1650.0, 60000.0, 60000.0 * (1 - 1.3e-4))
    h = handling(car)
    assert h.steer_behaviour == "oversteer"
    assert h.critical_speed > 1000.0
    assert critical_speed_on_locus(car) == pytest.approx(h.critical_speed, rel=1e-10)


def test_critical_speed_errors():
    demo = Vehicle.from_preset("oversteer-demo")
    v_c = handling(demo).critical_speed
    with pytest.raises(CriticalSpeedError, match="critical speed"):
        steady_state_gains(demo, v_c)
    with pytest.raises(CriticalSpeedError):
        steady_state_gains(demo, [10.0, 1.2 * v_c])
    with pytest.warns(NearCriticalSpeedWarning):
        steady_state_gains(demo, 0.99 * v_c)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        steady_state_gains(demo, 0.9 * v_c)


def test_ramp_slope_and_lag(chapter_car):
    # G'(0) by finite differences of the frequency response at small s.
    v = 20.0
    plant = lateral_plant(chapter_car, v)
    h = 1e-5
    g_plus = np.ravel(ct.evalfr(plant, h))
    g_minus = np.ravel(ct.evalfr(plant, -h))
    slope = (g_plus - g_minus) / (2 * h)
    np.testing.assert_allclose(steady_state_derivative(chapter_car, v), slope, rtol=1e-7)
    g0 = steady_state_gains(chapter_car, v)
    np.testing.assert_allclose(lag_times(chapter_car, v), -slope / g0, rtol=1e-7)
    tau15 = lag_times(chapter_car, 15.0)
    assert np.isnan(tau15[2]) and np.isfinite(tau15[1])


def test_path_model_honours_params(chapter_car):
    """python-control's params= swaps the car, as in steering-gainsched.py."""
    worse = chapter_car.replace(cornering_stiffness_rear=48000.0, mass=1200.0)
    t = np.linspace(0.0, 3.0, 61)
    u = np.vstack([np.full(t.size, 20.0), np.radians(1.0) * np.minimum(t, 1.0)])
    x0 = np.zeros(5)
    kw = {"solve_ivp_method": "DOP853", "solve_ivp_kwargs": {"rtol": 1e-10, "atol": 1e-12}}
    swapped = ct.input_output_response(path_model(chapter_car), t, u, x0,
                                       params={"cornering_stiffness_rear": 48000.0,
                                               "mass": 1200.0}, **kw)
    ref = ct.input_output_response(path_model(worse), t, u, x0, **kw)
    nominal = ct.input_output_response(path_model(chapter_car), t, u, x0, **kw)
    np.testing.assert_allclose(swapped.outputs["a_y"], ref.outputs["a_y"], rtol=1e-12, atol=0)
    assert np.max(np.abs(nominal.outputs["a_y"] - ref.outputs["a_y"])) > 1e-3
    assert path_model(chapter_car).params == vehicle_params(chapter_car)


def test_params_without_defaults():
    with pytest.raises(VehicleParameterError, match=r"missing \['yaw_inertia'\]"):
        params_array({"mass": 1.0, "a1": 1.0, "a2": 1.0, "cornering_stiffness_front": 1.0,
                      "cornering_stiffness_rear": 1.0})


@pytest.mark.parametrize(("row", "col", "value", "field"), [
    (0, 0, -1000.0, "mass"), (2, 4, 0.0, "cornering_stiffness_front"),
    (1, 3, np.nan, "yaw_inertia")])
def test_batch_validates_its_rows(chapter_car, row, col, value, field):
    p = np.array([chapter_car.params] * 3)
    p[row, col] = value
    with pytest.raises(VehicleParameterError, match=rf"params\[{row}\]: {field} must be between"):
        steady_state_gains_batch(p, 20.0)
    with pytest.raises(VehicleParameterError, match=r"shape \(n, 6\)"):
        steady_state_gains_batch(chapter_car.params, 20.0)


def test_family_is_callable_iterable_and_names_its_systems(chapter_car):
    fam = LateralPlantFamily(chapter_car, [10.0, 20.0, 30.0])
    assert [sys.name for sys in fam] == ["chapter @ v_x=10 m/s", "chapter @ v_x=20 m/s",
                                         "chapter @ v_x=30 m/s"]
    g = fam(12.5)  # any speed, not only the grid: exact, no interpolation
    assert g.name == "chapter @ v_x=12p5 m/s"  # python-control forbids '.' in names
    _, b = state_matrices(chapter_car.params, 12.5)
    np.testing.assert_allclose(g.B[:, 0], b, rtol=1e-15)
    np.testing.assert_allclose(fam.steady_state_gains(), fam.dcgain(), rtol=1e-12)
    # python-control's own Bode plot labels each speed by its system name.
    cplt = ct.bode_plot(fam.frequency_response(np.geomspace(0.1, 10.0, 20)))
    legend = cplt.axes[0, 0].get_legend()
    assert [t.get_text() for t in legend.get_texts()] == [sys.name for sys in fam]


def test_lateral_plant_points_a_speed_grid_to_the_family(chapter_car):
    with pytest.raises(OperatingPointError, match=r"for a speed grid use LateralPlantFamily"):
        lateral_plant(chapter_car, [10.0, 20.0, 30.0])


@pytest.mark.parametrize("v_x", [5.0, 17.0, 33.0])
def test_lpv_system_frozen_at_a_speed_is_the_lateral_plant(chapter_car, v_x):
    lpv = lateral_plant_lpv(chapter_car)
    frozen = ct.linearize(lpv, [0.0, 0.0], [v_x, 0.0], copy_names=True)
    ref = lateral_plant(chapter_car, v_x)
    assert frozen.state_labels == ["v_y", "r"] and frozen.input_labels == ["v_x", "delta"]
    np.testing.assert_allclose(frozen.A, ref.A, rtol=1e-7)
    np.testing.assert_allclose(frozen[:, "delta"].B, ref.B, rtol=1e-7)
    np.testing.assert_allclose(frozen.C, ref.C, rtol=1e-7)
    np.testing.assert_allclose(frozen[:, "delta"].D, ref.D, atol=1e-7)


def test_lpv_system_with_a_speed_ramp_matches_solve_ivp(chapter_car):
    """The scheduling input at work: v_x 10 -> 25 m/s, against the hand-written core."""
    from scipy.integrate import solve_ivp

    t = np.linspace(0.0, 4.0, 201)
    v = 10.0 + 3.75 * t
    delta = np.radians(1.0) * np.minimum(t, 1.0)
    resp = ct.input_output_response(lateral_plant_lpv(chapter_car), t, np.vstack([v, delta]),
                                    [0.0, 0.0], solve_ivp_method="DOP853",
                                    solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-13})

    def rhs(tt, x):
        a, b = state_matrices(chapter_car.params, 10.0 + 3.75 * tt)
        return a @ x + b * np.radians(1.0) * min(tt, 1.0)

    ref = solve_ivp(rhs, (0.0, 4.0), [0.0, 0.0], method="DOP853", t_eval=t, rtol=1e-11,
                    atol=1e-13)
    np.testing.assert_allclose(resp.states, ref.y, atol=1e-8)


def test_path_model_in_an_interconnect_from_rest(chapter_car):
    """A PI yaw-rate loop around the path model, from the zero state: all finite."""
    pi = ct.tf2ss(ct.tf([0.05, 0.5], [1, 0]), inputs="e", outputs="delta", name="pi")
    error = ct.summing_junction(inputs=["r_ref", "-r"], output="e", name="error")
    names = ["r", "a_y", "beta", "kappa", "delta"]
    loop = ct.interconnect([path_model(chapter_car), pi, error], inplist=["v_x", "r_ref"],
                           inputs=["v_x", "r_ref"], outlist=names, outputs=names,
                           check_unused=False)
    t = np.linspace(0.0, 5.0, 251)
    u = np.vstack([np.full(t.size, 20.0), np.where(t > 1.0, 0.1, 0.0)])
    resp = ct.input_output_response(loop, t, u, 0.0)
    assert np.all(np.isfinite(resp.outputs))
    assert resp.outputs["r"][-1] == pytest.approx(0.1, rel=0.02)  # the PI loop tracks it


def test_path_model_linearizes_to_finite_matrices(chapter_car):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from 0 * inf
        lin = ct.linearize(path_model(chapter_car), np.zeros(5), [20.0, 0.0], copy_names=True)
    assert np.all(np.isfinite(lin.C)) and np.all(np.isfinite(lin.D))
    assert lin.output_labels == list(PATH_OUTPUTS[:-4])
    g = lateral_plant(chapter_car, 20.0)
    np.testing.assert_allclose(lin.A[:2, :2], g.A, rtol=1e-6)
    # the ICR, where wanted, is an option (inf on straights)
    full = path_model(chapter_car, icr=True)
    assert full.output_labels[-4:] == ["x_0", "y_0", "X_0", "Y_0"]


def test_one_critical_speed_guard_for_every_caller():
    # Every entry that needs a steady state refuses v_c with the one error type,
    # naming the argument the speed came from.
    from lazyveh_ctrl import roads, speed_profile
    from lazyveh_ctrl.failure import failure_level
    from lazyveh_ctrl.nonlinear import nonlinear_steady_state

    demo = Vehicle.from_preset("oversteer-demo")
    v_c = handling(demo).critical_speed
    road = roads.Road([roads.Line(50.0)])
    calls = {
        "v_x": lambda: steady_state_gains(demo, v_c),
        "v_x_max": lambda: speed_profile.limit(demo, road, a_y_max=4.0, a_x_min=-3.0,
                                             a_x_max=2.0, v_x_max=v_c),
        "levels": lambda: failure_level(demo, road, [10.0, v_c]),
        "v_x ": lambda: nonlinear_steady_state(demo, v_c, 0.01),
    }
    for name, call in calls.items():
        with pytest.raises(CriticalSpeedError, match=rf"^{name.strip()} must be below the "
                           rf"critical speed 27.3861 m/s of .* by a relative 1e-08"):
            call()
    below = (1 - 2 * CRITICAL_MARGIN) * v_c
    with pytest.warns(NearCriticalSpeedWarning):  # just inside the margin: no error
        steady_state_gains(demo, below)
    with pytest.raises(CriticalSpeedError):
        steady_state_gains(demo, (1 - 0.5 * CRITICAL_MARGIN) * v_c)


def test_the_critical_comparison_is_written_once():
    import ast
    import pathlib

    import lazyveh_ctrl

    root = pathlib.Path(lazyveh_ctrl.__file__).parent
    hits = []
    for path in root.rglob("*.py"):
        text = path.read_text()
        if "CRITICAL_MARGIN" not in text:  # no such name, no such comparison
            continue
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Compare) and "CRITICAL_MARGIN" in {
                    n.id for n in ast.walk(node) if isinstance(n, ast.Name)}:
                hits.append((path.name, node.lineno))
    assert len(hits) == 1, hits
    assert hits[0][0] == "plant.py"


def test_every_system_takes_the_speed_before_the_steer(chapter_car):
    # one signal order for the package (python-control's steering-gainsched.py and
    # Maneuver(time, v_x, delta)): v_x first, then the steer, then any other input
    from lazyveh_ctrl import Tire, roads, steering
    from lazyveh_ctrl.nonlinear import nonlinear_path_model
    from lazyveh_ctrl.plant import lateral_plant_lpv as lpv

    fiala = chapter_car.replace(tire=Tire("fiala", mu=0.9, cg_height=0.5))
    systems = {
        "lateral_plant_lpv": lpv(chapter_car),
        "path_model": path_model(chapter_car),
        "path_model icr": path_model(chapter_car, icr=True),
        "nonlinear_path_model": nonlinear_path_model(fiala),
        "closed_loop_system": steering.closed_loop_system(chapter_car, roads.chapter_road_2()),
        "road_error_system": steering.road_error_system(roads.chapter_road_2()),
    }
    for name, sys in systems.items():
        assert sys.input_labels[0] == "v_x", name
        if name != "road_error_system":  # the plant's outputs after the speed, no steer
            assert sys.input_labels[1] in ("delta", "delta_ff"), name
    assert systems["nonlinear_path_model"].input_labels == ["v_x", "delta", "a_x"]
    # the same order in the numbers: u = (v_x, delta) drives the LPV plant at v_x
    u = [20.0, 0.01]
    x = [0.1, 0.05]
    a, b = state_matrices(chapter_car.params, 20.0)
    np.testing.assert_allclose(systems["lateral_plant_lpv"].dynamics(0.0, x, u),
                               a @ x + b * 0.01, rtol=1e-12)


def test_family_is_stable_exactly_below_the_critical_speed(random_cars):
    # the poles' verdict against the closed form v_c = sqrt(-1/K), eq. (1.30)
    cars = [c.replace(a1=c.a2 * 1.4) for c in random_cars(8)]
    for car in cars:
        v_c = handling(car).critical_speed
        speeds = v_c * np.array([0.2, 0.9, 0.999, 1.001, 1.5])
        np.testing.assert_array_equal(LateralPlantFamily(car, speeds).stable(),
                                      [True, True, True, False, False])
    assert LateralPlantFamily(Vehicle.from_preset("chapter"), [1.0, 100.0]).stable().all()


# -- issue 18: the critical speed at the edge ---------------------------------------------------

def test_the_critical_speed_at_the_edge_handling_of_an_extreme_oversteer_car():
    """Issue 18: handling() gave critical_speed None where the closed form was 0.0224 m/s.

    The locus search starts at 0.05 m/s, above it; with the closed form as the one value
    (critical_speeds, eq. 1.30) that goes away.
    """
    # the probe's car: K = m/l^2 (a2/C1 - a1/C2) = -1999.9 s^2/m^2, v_c = 0.0224 m/s; its
    # rear stiffness 500 N/rad is below today's PARAMETER_RANGES, so it is no Vehicle
    probe = np.array([2e5, 0.05, 0.05, 10.0, 1e7, 500.0])
    k = probe[0] / 0.1**2 * (0.05 / 1e7 - 0.05 / 500.0)
    assert float(critical_speeds(probe)) == pytest.approx(np.sqrt(-1 / k), rel=1e-14)
    assert round(float(critical_speeds(probe)), 4) == 0.0224
    with pytest.raises(VehicleParameterError, match="cornering_stiffness_rear"):
        Vehicle(*probe)
    # the most extreme oversteer car of the ranges: v_c = 0.1001 m/s, the closed form, which
    # the pole locus (an independent path) confirms
    car = Vehicle(2e5, 0.05, 0.05, 10.0, 1e7, 1e4)
    h = handling(car)
    assert h.steer_behaviour == "oversteer"
    k = car.mass / car.wheelbase**2 * (car.a2 / 1e7 - car.a1 / 1e4)            # eq. (1.31)
    assert h.critical_speed == pytest.approx(np.sqrt(-1 / k), rel=1e-14)        # eq. (1.30)
    assert h.critical_speed == float(critical_speeds(car.params))
    assert critical_speed_on_locus(car) == pytest.approx(h.critical_speed, rel=1e-10)
    with pytest.raises(CriticalSpeedError, match="critical speed 0.10005 m/s"):
        steady_state_gains(car, 0.2)
