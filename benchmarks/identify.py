"""Identification from a drive log (issue 22): accuracy and calibration of the intervals.

Two measurements on synthetic logs of a car (the chapter car with C1 = 55000 and C2 =
70000 N/rad) fitted from the chapter car as the prior (C1 = C2 = 60000 N/rad), on the fast
engine, white noise of 0.1 deg/s on r and 0.05 m/s^2 on a_y:

1. a ``--minutes`` log (default 10) at 10, 20 and 30 m/s sampled at 0.01 s with the
   steer quantised to 0.1 deg (goal: C1, C2 within 2 %), and its CPU time;
2. ``--n`` seeded 60 s logs (default 100) at 0.05 s: how often the 95 % intervals of C1
   and C2 cover the truth (goal 90-99 %: calibrated, not only narrow), without the
   quantisation (the noise the covariance models) and with it (an error in the input,
   which the output-error covariance does not hold: the coverage drops).

    python benchmarks/identify.py [--n 100] [--minutes 10]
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100, help="seeded logs (default 100)")
    ap.add_argument("--minutes", type=float, default=10.0,
                    help="length of the long log [min] (default 10)")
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


if __name__ == "__main__":
    main()
