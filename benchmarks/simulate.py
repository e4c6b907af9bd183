"""Simulation engines compared in one run.

Run: python benchmarks/simulate.py  (``--quick``: the two single-car cases only)

Times ``simulate(engine="fast")``, ``ct.input_output_response`` at its default
tolerances and ``solve_ivp`` (RK45) at rtol = atol = 1e-8, on a 35 s maneuver at
constant speed and on the chapter's Maneuver 1. Errors are measured against
a DOP853 reference (rtol 1e-13, atol 1e-14, max_step 0.05 s) that restarts at
every input kink.
It also times a batch of 10,000 vehicles with a seeded +-20 % parameter
spread on the 35 s maneuver, at the kernel and through ``simulate(outputs=["a_y"])``
(the light result; the full result of 19 signals is refused by ``max_bytes``).
Last, the saturating tires: ``simulate_nonlinear`` (its engines are scipy's
``solve_ivp``, the package's DOP853 on floats, ``dop853``, the default where
the run is not stiff, its RK4 on floats, ``rk4``, and python-control; the fast
engine is the linear model's) on the chapter's Maneuver 2 against the linear
fast engine (``dop853`` and ``rk4`` also against ``solve_ivp`` and their
position error against that DOP853 run), and
``follow_road`` on road 2 with a Fiala or Pacejka plant (the closed-loop RK4
kernel with the tire law in place of eq. 1.14) against the linear plant.
The goals are goals, not tests.
"""

import dataclasses
import math
import resource
import sys
from pathlib import Path

import control as ct
import numpy as np
from scipy.integrate import solve_ivp

from lazyveh_ctrl import (
    Maneuver,
    Tire,
    Vehicle,
    follow_road,
    maneuvers,
    path_model,
    roads,
    simulate,
)
from lazyveh_ctrl.core.integrate import simulate_path
from lazyveh_ctrl.errors import ResultSizeError
from lazyveh_ctrl.nonlinear import simulate_nonlinear
from lazyveh_ctrl.plant import path_outputs
from lazyveh_ctrl.simulation import _rhs_factory, _run_scipy

sys.path.insert(0, str(Path(__file__).resolve().parent))
from issue19_table import at_most, best, faster  # noqa: E402


def constant_speed_35s():
    d = math.radians(2.0)
    return Maneuver.from_breakpoints(
        v_x=[(0.0, 20.0)], delta=[(0, 0), (2, d), (10, d), (14, -d), (22, -d), (24, 0), (35, 0)],
        name="35 s slalom at 20 m/s")


def run_case(car, m, goal):
    t = simulate(car, m).time
    x0 = m.initial_state(car)
    v, d = m.inputs(t)
    # DOP853 needs restarts at the kinks and a bounded step to be a 1e-10 reference.
    ref = _run_scipy(car, t, v, d, x0, "DOP853", {"rtol": 1e-13, "atol": 1e-14,
                                                  "max_step": 0.05})
    sys = path_model(car)
    rhs = _rhs_factory(car)
    rows = []
    t_fast, fast = best(lambda: simulate(car, m, engine="fast").states, 200)
    rows.append(("simulate(engine='fast')", t_fast, fast))
    t_ct, ctl = best(lambda: ct.input_output_response(sys, t, np.vstack([v, d]), x0).states, 3)
    rows.append(("ct.input_output_response (default)", t_ct, ctl))
    t_ivp, ivp = best(lambda: solve_ivp(rhs, (t[0], t[-1]), x0, t_eval=t, args=(t, v, d),
                                        rtol=1e-8, atol=1e-8).y, 3)
    rows.append(("solve_ivp RK45 rtol=atol=1e-8", t_ivp, ivp))
    print(f"\n{m.name or m.description}  ({t.size} samples, {t[-1] - t[0]:g} s)")
    print(f"{'engine':38s} {'time [ms]':>10} {'pos err [m]':>12} {'v_y,r err':>10} "
          f"{'fast is x faster':>17}")
    for label, sec, states in rows:
        pos = np.max(np.hypot(states[2] - ref[2], states[3] - ref[3]))
        vel = np.max(np.abs(states[:2] - ref[:2]))
        print(f"{label:38s} {sec * 1e3:10.2f} {pos:12.2e} {vel:10.2e} {sec / t_fast:17.1f}")
    # What bounds the ratio: simulate() = grid and inputs + kernel + outputs + the
    # TimeResponseData python-control builds (best of 200 each, same process).
    _, split = parts(car, m)
    print(f"  simulate(engine='fast') {t_fast * 1e3:.2f} ms = "
          + " + ".join(f"{k} {v * 1e3:.2f}" for k, v in split.items())
          + f" ms; python-control is {t_ct / split['kernel']:.0f}x the kernel alone")
    ratio = t_ct / t_fast
    print(f"  issue 19 row: simulate {t_fast * 1e3:.2f} ms = {ratio:.0f}x faster than "
          f"ct.input_output_response ({t_ct * 1e3:.0f} ms, this run); goal >= {goal}x: "
          f"{'met' if ratio >= goal else 'NOT met'} (numpy kernel)")


def parts(car, m, repeat=200):
    """``simulate(car, m)`` [s] and what it is made of: grid and inputs, kernel, outputs, rest."""
    t_fast, resp = best(lambda: simulate(car, m), repeat)
    t = resp.time
    v, d = m.inputs(t)
    x0 = m.initial_state(car)
    params = car.params[None]
    t_grid, _ = best(lambda: (m.timepts(), m.inputs(t)), repeat)
    t_kernel, states = best(lambda: simulate_path(params, t, v, d, x0[None]), repeat)
    t_out, _ = best(lambda: path_outputs(params[:, None, :], v, d,
                                         np.moveaxis(states, 1, 0)), repeat)
    return t_fast, {"grid and inputs": t_grid, "kernel": t_kernel, "12 outputs": t_out,
                    "TimeResponseData and checks": t_fast - t_grid - t_kernel - t_out}


def issue19_constant_speed(quick=False):
    """Issue 19's row: simulate on the 35 s maneuver against ct.input_output_response."""
    car = Vehicle.from_preset("chapter")
    m = constant_speed_35s()
    simulate(car, m)  # warm the caches
    t = simulate(car, m).time
    x0 = m.initial_state(car)
    u = np.vstack(m.inputs(t))
    sys_ = path_model(car)
    t_ct, _ = best(lambda: ct.input_output_response(sys_, t, u, x0), 1 if quick else 3)
    t_fast, split = parts(car, m, 50 if quick else 200)
    where = ", ".join(f"{k} {v * 1e3:.2f}" for k, v in split.items())
    return faster("simulate, 35 s constant-speed maneuver", f"{t.size} samples, best of "
                  f"{50 if quick else 200} (peer best of {1 if quick else 3})", t_fast,
                  "ct.input_output_response", t_ct, 100,
                  f"per call [ms]: {where}; the kernel is {t_ct / split['kernel']:.0f}x the peer")


def issue19_speed_ramp(quick=False):
    """Issue 19's row (lpv): simulate on the chapter speed ramp (varying v_x, 801 samples)
    against ct.input_output_response, both measured against DOP853 at rtol 1e-12
    (tests/reference.py); what simulate's time is made of."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from reference import piecewise_dop853

    car = Vehicle.from_preset("chapter")
    m = maneuvers.chapter_speed_ramp(car)
    resp = simulate(car, m)  # warm the caches
    t, x0 = resp.time, m.initial_state(car)
    v, d = m.inputs(t)
    ref = piecewise_dop853(car.params, t, v, d, x0)
    sys_ = path_model(car)
    t_ct, peer = best(lambda: ct.input_output_response(sys_, t, np.vstack([v, d]), x0),
                      1 if quick else 3)
    repeat = 50 if quick else 200
    t_fast, split = parts(car, m, repeat)

    def error(states):
        return (float(np.max(np.abs(states[:2] - ref[:2]))),
                float(np.max(np.hypot(states[2] - ref[2], states[3] - ref[3]))))

    ours, theirs = error(resp.states), error(peer.states)
    where = ", ".join(f"{k} {v * 1e3:.2f}" for k, v in split.items())
    return faster("simulate, chapter speed ramp (varying v_x)",
                  f"{t.size} samples, best of {repeat} (peer best of {1 if quick else 3}); "
                  f"from DOP853 at 1e-12: simulate {ours[0]:.1e} m/s, {ours[1]:.1e} m (before "
                  f"item 2: 2.5e-12, 2.4e-10), the peer {theirs[0]:.1e} m/s, {theirs[1]:.1e} m",
                  t_fast, "ct.input_output_response", t_ct, 50,
                  f"per call [ms]: {where}; the kernel (~400 distinct sixth-order Magnus "
                  f"step maps, componentwise, a banded solve, the quadrature) is "
                  f"{t_ct / split['kernel']:.0f}x the peer")


def batch(car, m, n=10_000):
    rng = np.random.default_rng(20261213)
    params = car.params * (1 + 0.2 * rng.uniform(-1, 1, (n, 6)))
    cars = [Vehicle(*p) for p in params]
    simulate(cars[:10], m)
    t = simulate(car, m).time
    v, d = m.inputs(t)
    x0 = np.zeros((n, 5))
    t_core, _ = best(lambda: simulate_path(params, t, v, d, x0), 3)
    print(f"\nbatch of {n:,} vehicles (+-20 % seeded spread), {m.name}, {t.size} samples:")
    print(f"  engine kernel core.integrate.simulate_path: {t_core:.2f} s (best of 3)")
    try:
        simulate(cars, m)
    except ResultSizeError as exc:
        print(f"  simulate() full result: refused by max_bytes ({exc})"[:160] + "...")
    t_batch, resp = best(lambda: simulate(cars, m, outputs=["a_y"]), 1)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
    print(f"  simulate(outputs=['a_y']) -> light TimeResponseData: {t_batch:.2f} s "
          f"({resp.outputs.nbytes / 2**30:.2f} GiB of outputs; peak RSS of this process so "
          f"far {peak:.2f} GiB)")
    return t_core


def saturating(car):
    shape = {"C_front": 1.3507, "E_front": -0.0074722, "C_rear": 1.3507, "E_rear": -0.0074722}
    m2 = maneuvers.chapter_steer_ramp(car)
    t_lin, _ = best(lambda: simulate(car, m2), 10)
    road = roads.chapter_road_2()
    t_follow, _ = best(lambda: follow_road(car, road, 22.0, law="inverse", feedback="lqr"), 3)
    print(f"\nsaturating tires (mu 0.9); linear: simulate fast {t_lin * 1e3:.1f} ms on "
          f"{m2.name}, follow_road inverse + lqr on road 2 at 22 m/s {t_follow * 1e3:.0f} ms")
    for tire in (Tire("fiala", mu=0.9), Tire("pacejka", mu=0.9, **shape)):
        sat = dataclasses.replace(car, tire=tire)
        t_sc, ref = best(lambda sat=sat: simulate_nonlinear(sat, m2, engine="scipy"), 3)
        t_rk, rk = best(lambda sat=sat: simulate_nonlinear(sat, m2, engine="rk4"), 5)
        pos = np.max(np.hypot(rk.states[2] - ref.states[2], rk.states[3] - ref.states[3]))
        t_dp, dp = best(lambda sat=sat: simulate_nonlinear(sat, m2, engine="dop853"), 10)
        pos_dp = np.max(np.hypot(dp.states[2] - ref.states[2], dp.states[3] - ref.states[3]))
        t_ct, _ = best(lambda sat=sat: simulate_nonlinear(sat, m2, engine="control"), 1)
        t_fl, _ = best(lambda sat=sat: follow_road(car, road, 22.0, law="inverse",
                                                   feedback="lqr", plant=sat), 1)
        print(f"  {tire.model:8s} simulate_nonlinear scipy {t_sc * 1e3:7.0f} ms "
              f"({t_sc / t_lin:5.0f}x the linear fast engine), control {t_ct * 1e3:7.0f} ms; "
              f"follow_road kernel {t_fl * 1e3:6.0f} ms ({t_fl / t_follow:4.1f}x linear)")
        print(f"  {tire.model:8s} simulate_nonlinear rk4 (numpy-free RK4 on floats) "
              f"{t_rk * 1e3:5.1f} ms = {t_rk / t_lin:4.1f}x the linear fast engine, "
              f"{t_sc / t_rk:4.1f}x faster than scipy; {pos:.1e} m from DOP853 at 1e-12; "
              "4 stages a 0.01 s step, each a Python-level tire-law pair")
        print(f"  {tire.model:8s} simulate_nonlinear dop853 (the default: DOP853 on floats) "
              f"{t_dp * 1e3:5.1f} ms = {t_dp / t_lin:4.1f}x the linear fast engine (goal <= "
              f"5x), {t_sc / t_dp:4.0f}x faster than scipy; {pos_dp:.1e} m from DOP853 at 1e-12")


def issue19_saturating(quick=False):
    """Issue 19's row: simulate_nonlinear (default engine, dop853) against the linear fast
    engine on the chapter steer ramp, Fiala and Pacejka, CPU time; the accuracy against
    DOP853 at rtol 1e-12 there and on a limit steer whose rear axle passes its peak slip
    (the car spins)."""
    import time

    from lazyveh_ctrl.tires import axle_peak_slips

    shape = {"C_front": 1.3507, "E_front": -0.0074722, "C_rear": 1.3507, "E_rear": -0.0074722}
    car = Vehicle.from_preset("chapter")
    m2 = maneuvers.chapter_steer_ramp(car)
    spin = Maneuver.from_breakpoints(v_x=[(0.0, 20.0)], delta=[(0.0, 0.0), (0.3, 0.15),
                                                               (3.0, 0.15)], name="spin")
    repeat = 20 if quick else 100
    t_lin, _ = best(lambda: simulate(car, m2), repeat, time.process_time)
    worst, errors, times, rear = 0.0, [], [], []
    for tire in (Tire("fiala", mu=0.9), Tire("pacejka", mu=0.9, **shape)):
        sat = dataclasses.replace(car, tire=tire)
        t_sat, fast = best(lambda sat=sat: simulate_nonlinear(sat, m2), repeat,
                           time.process_time)
        times.append(f"{tire.model} {t_sat * 1e3:.2f} ms")
        worst = max(worst, t_sat)
        for m, resp in ((m2, fast), (spin, simulate_nonlinear(sat, spin))):
            ref = simulate_nonlinear(sat, m, engine="scipy")  # DOP853 at rtol 1e-12
            errors.append(float(np.max(np.hypot(resp.states[2] - ref.states[2],
                                                resp.states[3] - ref.states[3]))))
            if m is spin:
                slip = np.abs(ref.states[0] - car.a2 * ref.states[1]) / 20.0
                peak = axle_peak_slips(tire.model, sat.params, **tire.law_params())[1]
                rear.append(float(np.max(slip) / peak))
    row = at_most("simulate_nonlinear (Fiala, Pacejka; chapter steer ramp), default engine",
                  f"{m2.name}, CPU best of {repeat}: {', '.join(times)}; engine "
                  f"{fast.title.split('(')[1].split(',')[0]}; from DOP853 at 1e-12: ramp "
                  f"{errors[0]:.1e} / {errors[2]:.1e} m, 3 s limit steer (rear slip "
                  f"{rear[0]:.1f} / {rear[1]:.1f}x its peak) {errors[1]:.1e} / {errors[3]:.1e} "
                  "m (goal 1e-6)", worst, "linear fast engine", t_lin, 5,
                  "about 65 DOP853 steps of 15 tire-law pairs on Python floats, and the "
                  "TimeResponseData")
    row.met = row.met and max(errors) <= 1e-6
    return row


def main():
    car = Vehicle.from_preset("chapter")
    m35 = constant_speed_35s()
    simulate(car, m35)  # warm the caches
    run_case(car, m35, goal=100)
    run_case(car, maneuvers.chapter_speed_ramp(car), goal=50)
    if "--quick" in sys.argv:  # the two issue-19 rows of simulate() only
        return
    batch(car, m35)
    saturating(car)


if __name__ == "__main__":
    main()
