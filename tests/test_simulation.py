"""The fast engine against python-control and scipy, on every preset maneuver."""

import math
import warnings

import control as ct
import numpy as np
import pytest

from lazyveh_ctrl import (
    Maneuver,
    Vehicle,
    maneuvers,
    path_model,
    simulate,
    simulation,
    steady_state_gains,
)
from lazyveh_ctrl.errors import DivergenceError, ManeuverError, OptionError, ResultSizeError

POS_TOL = 1e-6   # m (issue 3, part 3)
VEL_TOL = 1e-8   # m/s and rad/s


def _all_presets(car):
    out = [maneuvers.chapter_speed_ramp(car), maneuvers.chapter_steer_ramp(car),
           maneuvers.chapter_merge(car)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for pair in maneuvers.scenario_pairs(car).values():
            out.extend(pair)
    return out


@pytest.fixture(scope="module")
def presets_chapter():
    car = Vehicle.from_preset("chapter")
    return car, _all_presets(car)


@pytest.mark.parametrize("reference", ["control", "scipy"])
def test_fast_agrees_with_references(presets_chapter, reference):
    car, mans = presets_chapter
    for m in mans:
        fast = simulate(car, m, engine="fast")
        ref = simulate(car, m, engine=reference)
        np.testing.assert_array_equal(fast.time, ref.time)
        dx = np.abs(fast.states - ref.states).max(axis=1)
        assert dx[0] <= VEL_TOL and dx[1] <= VEL_TOL, (m.name, m.description, dx)
        assert dx[2] <= POS_TOL and dx[3] <= POS_TOL, (m.name, m.description, dx)


def test_references_agree_other_vehicles():
    for name in ("cadillac-srx", "bmw-5-series", "oversteer-demo"):
        car = Vehicle.from_preset(name)
        m = maneuvers.chapter_steer_ramp(car, v_x=20.0)
        a = simulate(car, m, engine="fast").states
        b = simulate(car, m, engine="scipy").states
        np.testing.assert_allclose(a[:2], b[:2], atol=VEL_TOL, rtol=0)
        np.testing.assert_allclose(a[2:4], b[2:4], atol=POS_TOL, rtol=0)


def test_straight_driving_exact(chapter_car):
    m = Maneuver([0.0, 4.0, 10.0], [12.0, 20.0, 20.0], [0.0, 0.0, 0.0])
    r = simulate(chapter_car, m)
    t = r.time
    x_exact = np.where(t <= 4, 12 * t + t**2, 12 * 4 + 16 + 20 * (t - 4))
    np.testing.assert_allclose(r.outputs["X"], x_exact, rtol=0, atol=1e-9)
    assert np.max(np.abs(r.outputs["Y"])) == 0.0
    assert np.all(np.isinf(r.outputs["y_0"]))


def test_steady_circle_exact(chapter_car):
    v, d = 18.0, math.radians(1.5)
    m = Maneuver([0.0, 20.0], [v, v], [d, d])
    r = simulate(chapter_car, m)
    s = steady_state_gains(chapter_car, v)
    np.testing.assert_allclose(r.outputs["v_y"], s[0] * d, rtol=1e-12)
    np.testing.assert_allclose(r.outputs["r"], s[1] * d, rtol=1e-12)
    # The mass centre runs on a circle of radius |v| / r about a fixed centre.
    o = r.outputs
    speed = math.hypot(v, s[0] * d)
    vel_x = v * np.cos(o["psi"]) - o["v_y"] * np.sin(o["psi"])
    vel_y = v * np.sin(o["psi"]) + o["v_y"] * np.cos(o["psi"])
    cx, cy = o["X"] - vel_y / o["r"], o["Y"] + vel_x / o["r"]
    np.testing.assert_allclose(cx, cx[0], rtol=0, atol=1e-8)
    np.testing.assert_allclose(cy, cy[0], rtol=0, atol=1e-8)
    np.testing.assert_allclose(np.hypot(o["X"] - cx[0], o["Y"] - cy[0]), speed / (s[1] * d),
                               rtol=1e-10)
    # The chapter's ICR (1.48)-(1.49) uses R = v_x / r and beta = v_y / v_x:
    # it sits within O(beta^2) of that centre.
    beta = s[0] * d / v
    np.testing.assert_allclose(np.hypot(o["X_0"] - cx, o["Y_0"] - cy), 0.0,
                               atol=2 * beta**2 * speed / (s[1] * d))
    np.testing.assert_allclose(r.outputs["psi"], s[1] * d * r.time, rtol=1e-12, atol=1e-15)


def test_batch_matches_single(chapter_car, random_cars):
    cars = random_cars(5)
    m = maneuvers.chapter_speed_ramp(chapter_car)
    batch = simulate(cars, m)
    assert batch.outputs.shape == (12, 5, batch.time.size)
    assert batch.ntraces == 5
    for i, car in enumerate(cars):
        one = simulate(car, m)
        # Substeps follow the stiffest car of a batch: equal to the engine's accuracy.
        np.testing.assert_allclose(batch.states[:2, i], one.states[:2], rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch.states[2:4, i], one.states[2:4], rtol=0, atol=1e-7)
    mans = [maneuvers.chapter_steer_ramp(chapter_car), maneuvers.chapter_merge(chapter_car)]
    both = simulate(chapter_car, mans)
    assert both.outputs["a_y"].shape == (2, both.time.size)


def test_named_signals_and_control_reference(chapter_car):
    m = maneuvers.chapter_steer_ramp(chapter_car)
    r = simulate(chapter_car, m)
    assert r.output_labels[:5] == ["v_y", "r", "X", "Y", "psi"]
    assert r.input_labels == ["v_x", "delta"]
    ref = ct.input_output_response(path_model(chapter_car), r.time, r.inputs,
                                   m.initial_state(chapter_car), solve_ivp_method="DOP853",
                                   solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-12})
    np.testing.assert_allclose(r.outputs["a_y"], ref.outputs["a_y"], atol=1e-7)


def test_bad_calls(chapter_car):
    m = maneuvers.chapter_steer_ramp(chapter_car)
    with pytest.raises(OptionError, match="engine must be one of 'fast', 'control', 'scipy'; "
                                          "got 'euler'"):
        simulate(chapter_car, m, engine="euler")
    with pytest.raises(OptionError, match="outputs must be one of"):
        simulate(chapter_car, m, outputs=["yaw"])
    with pytest.raises(OptionError, match="at least one"):
        simulate(chapter_car, m, outputs=[])
    with pytest.raises(ValueError, match="equal length"):
        simulate([chapter_car] * 2, [m] * 3)
    with pytest.raises(TypeError):
        simulate("chapter", m)
    with pytest.raises(ManeuverError, match="strictly increasing"):
        simulate(chapter_car, m, timepts=[0.0, 1.0, 1.0])
    with pytest.raises(ManeuverError, match="finite"):
        simulate(chapter_car, m, timepts=[0.0, np.nan])


def _slalom_35s():
    d = math.radians(2.0)
    return Maneuver.from_breakpoints(
        v_x=[(0.0, 20.0)], delta=[(0, 0), (2, d), (10, d), (14, -d), (22, -d), (24, 0), (35, 0)],
        name="35 s slalom")


def test_light_result_keeps_only_the_signals_asked(chapter_car, random_cars):
    cars = random_cars(5)
    m = maneuvers.chapter_steer_ramp(chapter_car)
    full = simulate(cars, m)
    light = simulate(cars, m, outputs=["a_y", "psi"])
    assert light.output_labels == ["a_y", "psi"]
    # No state or input arrays at all (python-control's .states property needs them).
    assert light.x is None and light.u is None
    np.testing.assert_array_equal(light.outputs["a_y"], full.outputs["a_y"])
    np.testing.assert_array_equal(light.outputs["psi"], full.states["psi"])


def test_batch_runs_in_chunks_with_the_same_result(chapter_car, random_cars, monkeypatch):
    cars = random_cars(7)
    m = maneuvers.chapter_speed_ramp(chapter_car)
    whole = simulate(cars, m)
    monkeypatch.setattr(simulation, "CHUNK_TRACES", 3)
    chunked = simulate(cars, m)
    # A chunk may choose other internal steps (its stiffest car): equal to 1e-9.
    np.testing.assert_allclose(chunked.states, whole.states, rtol=0, atol=1e-9)
    np.testing.assert_allclose(chunked.outputs, whole.outputs, rtol=1e-9, atol=1e-9)


def test_too_large_a_result_is_refused_before_allocating(chapter_car):
    m = _slalom_35s()
    with pytest.raises(ResultSizeError, match=r"4.96 GiB \(10000 traces x 3501 samples x 19 "
                                              r"signals\), above max_bytes = 1 GiB"):
        simulate([chapter_car] * 10_000, m)
    with pytest.raises(ResultSizeError, match="outputs=\\['a_y'\\]"):
        simulate([chapter_car] * 10_000, m, outputs=["a_y"], max_bytes=10**8)


def test_memory_is_bounded_by_the_result_and_one_chunk(chapter_car, monkeypatch):
    """Peak memory beyond the light result itself does not grow with the batch."""
    import tracemalloc

    m = maneuvers.chapter_steer_ramp(chapter_car)
    monkeypatch.setattr(simulation, "CHUNK_TRACES", 16)
    overhead = []
    for n in (32, 512):
        tracemalloc.start()
        resp = simulate([chapter_car] * n, m, outputs=["a_y"])
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        # python-control holds one copy of the outputs and we hold one while it copies.
        overhead.append(peak - 2 * resp.outputs.nbytes)
    # 16 times the cars: a copy per car would grow it 16 times; one chunk does not.
    assert overhead[1] < 2.0 * overhead[0], overhead


@pytest.mark.parametrize("engine", ["fast", "control", "scipy"])
def test_every_engine_stops_a_diverging_run(engine):
    """Above the critical speed (27.4 m/s) every engine raises, naming signal and time."""
    import time

    car = Vehicle.from_preset("oversteer-demo")
    m = Maneuver([0.0, 1.0, 200.0], [40.0] * 3, [0.0, 0.01, 0.01], x0=np.zeros(5),
                 name="above v_c")
    start = time.perf_counter()
    with pytest.raises(DivergenceError, match=r"oversteer-demo: above v_c: v_y passed 1000 m/s "
                                              r"at t = 5\.2\d* s"):
        simulate(car, m, engine=engine)
    assert time.perf_counter() - start < 30.0  # stops at the bound, not after 200 s


def test_below_the_bound_a_fast_unstable_run_is_returned(chapter_car):
    # Above v_c but short: the states stay below the bound, nothing is refused.
    car = Vehicle.from_preset("oversteer-demo")
    m = Maneuver([0.0, 1.0, 2.0], [40.0] * 3, [0.0, 0.01, 0.01], x0=np.zeros(5))
    resp = simulate(car, m)
    assert 0 < np.max(np.abs(resp.states["v_y"])) < simulation.DIVERGENCE_BOUND


def test_single_trace_carry_equals_the_batched_one():
    """The float fast path of one trace gives the numpy recursion's numbers exactly."""
    from lazyveh_ctrl.core import integrate

    rng = np.random.default_rng(7)
    pb = 0.4 * rng.normal(size=(1, 3, 3))
    x0 = rng.normal(size=(1, 3))
    whole = rng.normal(size=(1, 3, 57))
    one = integrate._scan_carry(pb, x0, whole)
    two = integrate._scan_carry(np.repeat(pb, 2, 0), np.repeat(x0, 2, 0),
                                np.repeat(whole, 2, 0))
    np.testing.assert_array_equal(one[0], two[0])
    np.testing.assert_array_equal(two[0], two[1])


def test_an_implausibly_stiff_car_is_refused_not_ground_through(chapter_car):
    import time

    from lazyveh_ctrl.core import integrate
    from lazyveh_ctrl.vehicle import PARAMETER_RANGES

    # Every field inside its range, at its stiff end: far too light in yaw for its size.
    edge = {f: PARAMETER_RANGES[f][1] for f in ("a1", "a2", "cornering_stiffness_front",
                                                 "cornering_stiffness_rear")}
    stiff = chapter_car.replace(yaw_inertia=PARAMETER_RANGES["yaw_inertia"][0], **edge)
    start = time.perf_counter()
    with pytest.raises(ManeuverError, match=r"internal steps for this run, above the limit"):
        simulate(stiff, maneuvers.chapter_speed_ramp(chapter_car))
    assert time.perf_counter() - start < 5.0
    assert integrate.MAX_INTERNAL_STEPS == 10**7


# -- one simulate for every car (issue 17) ---------------------------------------------------
def _fiala(car, mu=0.9, cg_height=None):
    from lazyveh_ctrl import Tire

    return car.replace(tire=Tire("fiala", mu=mu, cg_height=cg_height))


def test_simulate_runs_a_saturating_car_on_its_own_plant(chapter_car):
    from lazyveh_ctrl.core.conventions import PATH_OUTPUTS
    from lazyveh_ctrl.nonlinear import simulate_nonlinear

    m = maneuvers.chapter_steer_ramp(chapter_car)
    car = _fiala(chapter_car)
    assert simulation.is_saturating(car) and not simulation.is_saturating(chapter_car)
    linear = simulate(chapter_car, m)
    resp = simulate(car, m)
    # the linear result's signals, in its order; the numbers the saturating plant's
    assert (resp.output_labels, resp.state_labels, resp.input_labels) == (
        linear.output_labels, linear.state_labels, linear.input_labels)
    np.testing.assert_array_equal(resp.time, linear.time)
    ref = simulate_nonlinear(car, m, outputs=list(PATH_OUTPUTS))
    np.testing.assert_array_equal(resp.outputs, ref.outputs)
    np.testing.assert_array_equal(resp.states, ref.states)
    np.testing.assert_array_equal(resp.inputs, linear.inputs)
    # at mu 0.9 the tire saturates near 0.5 g: a_y lies below the linear tire's, by
    # more than the engines' 1e-8
    gap = linear.outputs[PATH_OUTPUTS.index("a_y")] - resp.outputs[PATH_OUTPUTS.index("a_y")]
    assert gap[-1] > 0.05
    # the ICR is that of the saturating car's own motion: at the turn radius 1/kappa
    # (to first order in beta, eqs. 1.38, 1.41-1.42), not the linear car's
    kappa = resp.outputs[PATH_OUTPUTS.index("kappa")]
    y_0 = resp.outputs[PATH_OUTPUTS.index("y_0")]
    turning = np.abs(kappa) > 1e-3
    assert turning.sum() > 100
    np.testing.assert_allclose(y_0[turning] * kappa[turning], 1.0, rtol=1e-3)
    linear_y_0 = linear.outputs[PATH_OUTPUTS.index("y_0")]
    assert np.min(np.abs(y_0[turning] - linear_y_0[turning])[-100:]) > 1.0  # m
    # the python-control peer over the ramp and 2 s into the saturated hold (4 of 7.7 s)
    head = resp.time <= 4.0
    control = simulate(car, m, engine="control", outputs=["a_y", "r"], timepts=resp.time[head])
    rows = [PATH_OUTPUTS.index("a_y"), PATH_OUTPUTS.index("r")]
    np.testing.assert_allclose(control.outputs, resp.outputs[rows][:, head], rtol=0, atol=1e-7)
    with pytest.raises(OptionError, match="engine 'fast' is the linear tire's kernel.*fiala"):
        simulate(car, m, engine="fast")


def test_a_mixed_batch_runs_each_car_as_alone(chapter_car):
    # equalities only: a 3 s steer ramp into the wet tire's saturation (the chapter's
    # steer ramp is 7.7 s) serves as well
    m = Maneuver.from_breakpoints(v_x=[(0.0, 20.0)],
                                  delta=[(0.0, 0.0), (1.0, 0.0), (2.0, 0.05), (3.0, 0.05)],
                                  name="3 s steer ramp")
    wet = _fiala(chapter_car, mu=0.6)
    batch = simulate([chapter_car, wet, chapter_car], m, outputs=["a_y", "y_0"])
    assert batch.title == "simulate (fast and dop853, linear and fiala tires)"
    for i, car in enumerate((chapter_car, wet, chapter_car)):
        alone = simulate(car, m, outputs=["a_y", "y_0"])
        np.testing.assert_array_equal(batch.outputs[:, i], alone.outputs)
    # one saturating car's maneuvers: one stacked system, as simulate_nonlinear runs them
    from lazyveh_ctrl.nonlinear import simulate_nonlinear

    half = Maneuver(m.time, m.v_x, 0.5 * m.delta)
    both = simulate([wet, chapter_car, wet], [m, m, half], outputs=["r"])
    ref = simulate_nonlinear(wet, [m, half], timepts=both.time, outputs=["r"])
    np.testing.assert_array_equal(both.outputs["r"][[0, 2]], ref.outputs["r"])


def test_a_saturating_car_with_load_transfer_is_loaded_by_the_maneuvers_acceleration(
        chapter_car):
    from lazyveh_ctrl.nonlinear import simulate_nonlinear

    # the chapter's speed ramp up to the end of its rise and hold (4 of its 8 s): the
    # acceleration, its step at 2 s and the loads it moves are all in it
    full = maneuvers.chapter_speed_ramp(chapter_car)
    m = Maneuver(full.time[:3], full.v_x[:3], full.delta[:3], name="speed ramp, 4 s")
    car = _fiala(chapter_car, mu=1.0, cg_height=0.5)
    resp = simulate(car, m)
    ref = simulate_nonlinear(car, m)
    assert resp.input_labels == ["v_x", "delta"] and ref.input_labels[2] == "a_x"
    np.testing.assert_array_equal(ref.inputs[2], m.acceleration(ref.time))
    np.testing.assert_array_equal(resp.states, ref.states)
    static = simulate(_fiala(chapter_car, mu=1.0), m)
    assert np.max(np.abs(static.states[0] - resp.states[0])) > 1e-3  # the loads move


# -- issue 18: a stiff but valid car on the solve_ivp engines -------------------------------
def test_a_stiff_but_valid_car_runs_for_more_than_3_minutes(monkeypatch):
    """maneuver --engine scipy / control / --tire fiala on a tiny, very stiff car: the
    fastest mode against the step says stiff, so LSODA runs it (an explicit method asked
    for is refused with the reason); the fast engine's exact discretisation agrees.

    That it does not grind is counted, not timed: every ``solve_ivp`` call of the
    three runs is LSODA, with under 5,000 evaluations of the right-hand side in all
    (measured 4,663); DOP853's stability bound alone would need about 1.4e5 here
    (12 stages per step of at most ~3.5 / 2.05e5 s over 0.2 s).
    """
    import scipy.integrate

    from lazyveh_ctrl import Tire
    from lazyveh_ctrl.core import integrate
    from lazyveh_ctrl.vehicle import PARAMETER_RANGES

    low = {f: PARAMETER_RANGES[f][0] for f in ("mass", "a1", "a2", "yaw_inertia")}
    high = {f: PARAMETER_RANGES[f][1] for f in ("cornering_stiffness_front",
                                                 "cornering_stiffness_rear")}
    tiny = Vehicle(**low, **high, name="tiny")
    m = Maneuver([0.0, 0.08, 0.2], [1.0] * 3, [0.0, 0.01, 0.01], name="slow steer")
    rate = float(integrate.decay_rate_bound(tiny.params, 1.0))
    assert rate == 2.05e5  # (2e7 / 100 + 2 * 0.05^2 * 1e7 / 10) / (1 m/s)
    assert integrate.solve_ivp_options(None, tiny.params, m.v_x, 0.2)[0] == "LSODA"
    chapter = Vehicle.from_preset("chapter")  # not stiff: DOP853 as before
    assert integrate.solve_ivp_options(None, chapter.params, [10.0], 35.0)[0] == "DOP853"
    exact = simulate(tiny, m, engine="fast")
    calls, solve_ivp = [], scipy.integrate.solve_ivp

    def counted(*args, **kwargs):
        out = solve_ivp(*args, **kwargs)
        calls.append((kwargs.get("method"), out.nfev))
        return out

    monkeypatch.setattr(scipy.integrate, "solve_ivp", counted)
    for engine in ("scipy", "control"):
        resp = simulate(tiny, m, engine=engine)
        np.testing.assert_allclose(resp.states["v_y"], exact.states["v_y"], rtol=0, atol=1e-12)
        # a_y = P v_y / v_x + ...: P ~ 2e5 1/s amplifies v_y's last digits
        np.testing.assert_allclose(resp.outputs["a_y"], exact.outputs["a_y"], rtol=0, atol=5e-8)
    fiala = simulate(tiny.replace(tire=Tire("fiala", mu=0.9)), m)
    # DOP853 took minutes on the stiff car over 10 s; LSODA a few thousand evaluations
    assert {method for method, _ in calls} == {"LSODA"} and len(calls) == 5, calls
    assert sum(n for _, n in calls) < 5000, calls
    # the steer is small: the Fiala car is the linear one to a relative |F| / (3 mu F_z)
    np.testing.assert_allclose(fiala.outputs["a_y"], exact.outputs["a_y"], rtol=2e-3, atol=1e-9)
    with pytest.raises(OptionError, match=r"solve_ivp_kwargs: method 'RK45' is explicit and the "
                                          r"run is stiff: the car's lateral modes decay at up to "
                                          r"2\.05e\+05 1/s against steps of up to 0\.05 s"):
        simulate(tiny, m, engine="scipy", solve_ivp_kwargs={"method": "RK45", "max_step": 0.05})
