"""Identification from a drive log (issue 22): accuracy and calibration of the intervals.

Two measurements on synthetic logs of a car (the chapter car with C1 = 55000 and C2 =
70000 N/rad) fitted from the chapter car as the prior (C1 = C2 = 60000 N/rad), on the fast
engine, white noise of 0.1 deg/s on r and 0.05 m/s^2 on a_y:

1. a ``--minutes`` log (default 10) at 10, 20 and 30 m/s sampled at 0.01 s with the
   steer quantised to 0.1 deg (goal: C1, C2 within 2 %), and its CPU time;
2. ``--n`` seeded 60 s logs (default 100) at 0.05 s: how often the 95 % intervals of C1
   and C2 cover the truth (goal 90-99 %: calibrated, not only narrow), without the
   quantisation (the noise the covariance models) and with it (an error in the input,
   which the output-error covariance does not hold: the coverage drops);
3. a car nobody here wrote: CommonRoad's single-track drift model (``vehiclemodels``
   ``vehicle_dynamics_std``, BMW 320i parameter set 2, Pacejka tires with wheel spin and
   combined slip, speed held as in the chapter) driven through steer steps at 10, 20 and
   30 m/s: the understeer gradient of the steady fit against the slope of that model's
   own handling diagram at small a_y (its steady states solved directly), and the
   transient fit's yaw-rate RMS against the log's. Its tires make it neutral at small slip
   (one tire set, stiffness proportional to load), so the gradients are compared in
   deg/g, not relative.

    python benchmarks/identify.py [--n 100] [--minutes 10] [--no-commonroad]
"""

import argparse
import math
import os
import time

import numpy as np

from lazyveh_ctrl import Vehicle, identify, simulate
from lazyveh_ctrl.maneuvers import Maneuver

PRIOR = Vehicle.from_preset("chapter")
TRUE = PRIOR.replace(cornering_stiffness_front=55000.0, cornering_stiffness_rear=70000.0)
TRUTH = np.array([55000.0, 70000.0])


def synthetic_log(seed, duration, dt, quantum=None):
    """Speed blocks at 10, 20, 30 m/s, a random sine steer; noise on r and a_y."""
    rng = np.random.default_rng(seed)
    tk = np.arange(0.0, duration + 0.25, 0.5)
    vk = np.array([10.0, 20.0, 30.0])[np.minimum((tk / duration * 3).astype(int), 2)]
    dk = 0.03 * np.sin(2 * np.pi * tk / 4.0) + 0.01 * rng.standard_normal(tk.size)
    t = np.arange(0.0, duration + dt / 2, dt)
    run = simulate(TRUE, Maneuver(tk, vk, dk), timepts=t, outputs=["r", "a_y"])
    d = np.interp(t, tk, dk)
    if quantum is not None:
        d = np.round(d / quantum) * quantum
    noise = identify.PLAN_NOISE
    return identify.read_log({
        "time": t, "v_x": np.interp(t, tk, vk), "delta": d,
        "r": run.outputs[0] + noise["r"] * rng.standard_normal(t.size),
        "a_y": run.outputs[1] + noise["a_y"] * rng.standard_normal(t.size)})


def coverage(n, quantum):
    hits, errors, cpu = np.zeros(2), [], 0.0
    for seed in range(n):
        log = synthetic_log(seed, 60.0, 0.05, quantum)
        t0 = time.process_time()
        fit = identify.fit_transient(log, PRIOR)
        cpu += time.process_time() - t0
        hits += (fit.low <= TRUTH) & (TRUTH <= fit.high)
        errors.append(fit.values / TRUTH - 1)
    return hits / n, np.max(np.abs(errors), axis=0), cpu / n


def commonroad_log():
    """CommonRoad vehicle 2 through steer steps (0.5 s ramps, 3 s holds) at 10, 20, 30 m/s."""
    from scipy.integrate import solve_ivp
    from vehiclemodels.init_std import init_std
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
    from vehiclemodels.vehicle_dynamics_std import vehicle_dynamics_std

    p = parameters_vehicle2()
    levels, hold, ramp, dt = [0.0, 0.01, 0.02, -0.01, 0.015, 0.005, 0.0], 3.0, 0.5, 0.05

    def rhs(t, y, rate):
        f = vehicle_dynamics_std(list(y), [rate, 0.0], p)
        f[3] = 0.0  # the speed held (the chapter's assumption after eq. 1.14)
        return f

    times, states, offset = [], [], 0.0
    for v0 in (10.0, 20.0, 30.0):
        x = init_std([0.0, 0.0, 0.0, v0, 0.0, 0.0, 0.0], p)
        t0 = 0.0
        for k in range(len(levels) - 1):
            for length, rate in ((ramp, (levels[k + 1] - levels[k]) / ramp), (hold, 0.0)):
                te = t0 + np.arange(0.0, length - 1e-9, dt)
                sol = solve_ivp(rhs, (t0, t0 + length), x, method="LSODA", args=(rate,),
                                t_eval=np.append(te, t0 + length), rtol=1e-8, atol=1e-10)
                times.append(offset + sol.t[:-1])
                states.append(sol.y[:, :-1])
                x, t0 = sol.y[:, -1], t0 + length
        offset += t0
    y = np.concatenate(states, axis=1)
    v, beta = y[3], y[6]
    log = identify.read_log({"time": np.concatenate(times), "v_x": v * np.cos(beta),
                             "delta": y[2], "r": y[5], "beta": beta})
    return p, log


def commonroad_slope(p, v0, a_y=(0.25, 0.5, 1.0, 1.5)):
    """The slope d(delta - l kappa)/d a_y of CommonRoad's own steady states at v0."""
    from scipy.optimize import root
    from vehiclemodels.vehicle_dynamics_std import vehicle_dynamics_std

    from lazyveh_ctrl.core.model import GRAVITY

    ell, scale = p.a + p.b, p.I_y_w / (p.m * GRAVITY * p.R_w)
    pts = []
    for a in a_y:
        def residual(z, a=a):
            beta, delta, w_f, w_r = z
            f = vehicle_dynamics_std([0, 0, delta, v0, 0, a / v0, beta, w_f, w_r], [0, 0], p)
            return [f[6], f[5], f[7] * scale, f[8] * scale]

        beta, delta = root(residual, [0.0, 0.01, v0 / p.R_w, v0 / p.R_w], method="hybr",
                           options={"xtol": 1e-13}).x[:2]
        v_x = v0 * np.cos(beta)
        pts.append((a / v0 * v_x, delta - ell * a / v0 / v_x))
    pts = np.array(pts)
    return np.polyfit(pts[:, 0], pts[:, 1], 1)[0]


def commonroad_row():
    from lazyveh_ctrl.core.model import GRAVITY

    t0 = time.process_time()
    p, log = commonroad_log()
    cpu_log = time.process_time() - t0
    ell = p.a + p.b
    loads = np.array([p.m * GRAVITY * p.b, p.m * GRAVITY * p.a]) / ell
    c_lin = -p.tire.p_ky1 * loads  # its tires' slopes at zero slip
    prior = Vehicle(p.m, p.a, p.b, p.I_z, 0.8 * c_lin[0], 1.2 * c_lin[1], name="guess")
    t0 = time.process_time()
    steady = identify.fit_steady_state(log, prior)
    transient = identify.fit_transient(log, prior)
    cpu_fit = time.process_time() - t0
    deg_g = math.degrees(1.0) * GRAVITY
    slopes = [commonroad_slope(p, v) for v in (10.0, 20.0, 30.0)]
    u, se = steady.notes["understeer_gradient"], steady.stderr[0] * ell
    print(f"CommonRoad vehicle 2 (BMW 320i), {log.time.size} samples at 10/20/30 m/s, log "
          f"{cpu_log:.2f} CPU-s: steady understeer gradient {u * deg_g:+.4f} +- "
          f"{se * deg_g:.4f} deg/g; CommonRoad's own slope at a_y 0.25-1.5 m/s^2 "
          + ", ".join(f"{s * deg_g:+.4f}" for s in slopes) + " deg/g (10, 20, 30 m/s); "
          f"transient C1 {transient['C1']:.6g}, C2 {transient['C2']:.6g} N/rad (its tires' "
          f"zero-slip slopes {c_lin[0]:.6g}, {c_lin[1]:.6g}), yaw-rate RMS residual "
          f"{transient.residual_rms['r']:.3g} rad/s of a log RMS "
          f"{np.sqrt(np.mean(log.r**2)):.3g}; fits {cpu_fit:.2f} CPU-s")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100, help="seeded logs (default 100)")
    ap.add_argument("--minutes", type=float, default=10.0,
                    help="length of the long log [min] (default 10)")
    ap.add_argument("--no-commonroad", action="store_true",
                    help="skip the CommonRoad row (needs commonroad-vehicle-models)")
    args = ap.parse_args(argv)
    quantum = math.radians(0.1)
    print(f"load {os.getloadavg()[0]:.1f}; truth C1 = {TRUTH[0]:g}, C2 = {TRUTH[1]:g} N/rad; "
          "prior 60000, 60000 N/rad")
    log = synthetic_log(0, 60.0 * args.minutes, 0.01, quantum)
    t0 = time.process_time()
    fit = identify.fit_transient(log, PRIOR)
    cpu = time.process_time() - t0
    err = fit.values / TRUTH - 1
    print(f"{args.minutes:g} min log, {log.time.size} samples, 0.1 deg steer quantisation: "
          f"C1 {fit.values[0]:.6g} ({err[0]:+.3%}), C2 {fit.values[1]:.6g} ({err[1]:+.3%}) "
          f"[goal: within 2 %]; {fit.notes['nfev']} evaluations, {cpu:.2f} CPU-s")
    for label, q in (("white noise only", None), ("+ 0.1 deg quantisation", quantum)):
        cover, worst, per = coverage(args.n, q)
        print(f"{args.n} seeded 60 s logs, {label}: 95 % intervals cover C1 in "
              f"{cover[0]:.0%}, C2 in {cover[1]:.0%} [goal 90-99 %]; worst error "
              f"C1 {worst[0]:.2%}, C2 {worst[1]:.2%}; {per:.3f} CPU-s per fit")
    if not args.no_commonroad:
        commonroad_row()


if __name__ == "__main__":
    main()
