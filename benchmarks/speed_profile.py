"""Seeded Monte Carlo on chapter road 1 along the ``limit`` speed profile, against constant speed.

The same 10,000-car draw as ``monte_carlo.py`` (C +-20 %, m +-10 %, Iz +-10 %), law
"inverse" + LQR feedback, through ``sweep`` and the metrics-only mode of the
closed-loop kernel, twice in the same run:

* along ``speed_profile.limit(car, road 1, a_y_max=4, a_x_min=-3, a_x_max=2,
  v_x_max=30)``: the LPV kernel, the gains scheduled at every stage;
* at a constant speed equal to that profile's mean speed (road length over its
  duration), so that both runs cover the same road in the same time (with the
  road check off: that speed needs 5.1 m/s^2 on the tight arc).

It prints both wall times and their ratio (goal: the profile at most 2x the
constant speed), the grid sizes, and the worst cross-track errors to all their
digits. Then ``sweep('simulate')`` of the same draw on the chapter's speed ramp
against the same steer at the ramp's mean speed (the ratio: goal at most 2x), and
``issue19_varying_batch``, issue 19's row: the kernel on all states.

    python benchmarks/speed_profile.py [--n 10000] [--workers 2]
"""

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from lazyveh_ctrl import (
    Maneuver,
    Vehicle,
    follow_road,
    maneuvers,
    roads,
    speed_profile,
    steering,
    sweep,
)

SPREAD = {"cornering_stiffness_front": 0.2, "cornering_stiffness_rear": 0.2, "mass": 0.1,
          "yaw_inertia": 0.1}
LIMITS = {"a_y_max": 4.0, "a_x_min": -3.0, "a_x_max": 2.0, "v_x_max": 30.0}


def _timed_sweep(car, args, study="follow", **kw):
    chunk = -(-args.n // max(args.workers, 1))
    steering.clear_caches()  # the nominal setup is part of the timed sweep
    t0 = time.perf_counter()
    if args.workers > 1:
        with ProcessPoolExecutor(max_workers=args.workers) as ex:
            res = sweep(study, car, spread=SPREAD, n=args.n, seed=args.seed, executor=ex,
                        chunk_size=chunk, **kw)
    else:
        res = sweep(study, car, spread=SPREAD, n=args.n, seed=args.seed, chunk_size=chunk,
                    **kw)
    return res, time.perf_counter() - t0


def issue19_varying_batch(quick=False, kernel="numpy"):
    """Issue 19's row (lpv): ``simulate``'s kernel on 10,000 cars (seeded +-20 % spread) on
    the chapter speed ramp, all five states, against the same cars at a constant speed
    (the ramp's mean speed) on the same time grid; CPU time of both threads, the least of
    three rounds that run each case in turn (wall time beside it), the ramp on both
    kernels (the row's value is ``kernel``'s; the constant speed has one path, the
    blocked scan, on both), their agreement, and what the numpy ramp's time is made of
    (``python benchmarks/issue19.py --kernel numba``)."""
    import sys
    import time
    from pathlib import Path

    from lazyveh_ctrl.core import accel, integrate

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from issue19_table import at_most, best

    car = Vehicle.from_preset("chapter")
    m = maneuvers.chapter_speed_ramp(car)
    n = 500 if quick else 10_000
    rng = np.random.default_rng(20261213)
    params = car.params * (1 + 0.2 * rng.uniform(-1, 1, (n, 6)))
    t = m.timepts()
    v, d = m.inputs(t)
    x0 = np.zeros((n, 5))
    v_mean = np.full(t.size, float(np.trapezoid(v, t) / (t[-1] - t[0])))
    kernels = ("numpy", "numba") if kernel == "numba" else ("numpy",)
    runs = [("ramp", v, k) for k in kernels] + [("constant", v_mean, "numpy")]
    for _, speed, k in runs:  # warm the caches (and compile, or load numba's cache)
        integrate.simulate_path(params[:64], t, speed, d, x0[:64], kernel=k)
    # the runs in turn, three rounds, the least CPU and wall time of each: a load that
    # comes and goes meets every run alike (back to back, it met one more than another)
    times, results = {}, {}
    for _ in range(3):
        for name, speed, k in runs:
            c0, w0 = time.process_time(), time.perf_counter()
            results[name, k] = integrate.simulate_path(params, t, speed, d, x0, kernel=k)
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
            for clock, spent in ((time.process_time, cpu), (time.perf_counter, wall)):
                times[name, k, clock] = min(times.get((name, k, clock), np.inf), spent)
    agree = ""
    if kernel == "numba":
        a, b = results["ramp", "numpy"], results["ramp", "numba"]
        rel = np.max(np.abs(a - b), axis=(0, 2)) / np.max(np.abs(a), axis=(0, 2))
        agree = f"; numba against numpy: {float(rel.max()):.1e} relative (worst state)"
    # what the numpy ramp's CPU goes to: its step maps and the X, Y quadrature, one run
    spent = {"step maps": 0.0, "X, Y": 0.0}
    saved = integrate._lpv_table, integrate._positions_lpv6

    def timed(fn, key):
        def run(*args):
            t0 = time.thread_time()
            fn(*args)
            spent[key] += time.thread_time() - t0
        return run

    integrate._lpv_table = timed(saved[0], "step maps")
    integrate._positions_lpv6 = timed(saved[1], "X, Y")
    try:
        total = best(lambda: integrate.simulate_path(params, t, v, d, x0), 1,
                     time.process_time)[0]
    finally:
        integrate._lpv_table, integrate._positions_lpv6 = saved
    stiff = {"ramp": integrate._stiff_bounds(v[None]), "constant": integrate.MAX_STIFF_STEP}
    steps = integrate._substeps(params, t, v[None], None, stiff["ramp"])
    grid = {k: int(np.sum(integrate._substeps(params, t, s[None], None, stiff[k]))) + 1
            for k, s in (("ramp", v), ("constant", v_mean))}
    sub = (f"{int(steps.max())} substeps on the ramps below "
           f"{float(np.max(v[:-1][steps > 1])):.1f} m/s, the Magnus steps' stiffness rule; "
           "none where the speed is held" if steps.max() > 1 else "the samples: no substeps")
    rest = total - sum(spent.values())
    made = ", ".join(f"{k} {s / total:.0%}" for k, s in spent.items())
    cpu, wall = time.process_time, time.perf_counter
    peer = times["constant", "numpy", cpu]
    numpy_ramp = times["ramp", "numpy", cpu]
    return at_most("simulate batch, varying v_x (chapter speed ramp), all states",
                   f"{n:,} cars, {t.size} samples ({integrate._CPUS} threads), CPU-s; "
                   f"ramp on {kernel} {times['ramp', kernel, cpu]:.2f} s (wall "
                   f"{times['ramp', kernel, wall]:.2f} s)"
                   + (f", on numpy {numpy_ramp:.2f} s = {numpy_ramp / peer:.1f}x (wall "
                      f"{times['ramp', 'numpy', wall]:.2f} s); " if kernel != "numpy" else "; ")
                   + 
                   f"constant wall {times['constant', 'numpy', wall]:.2f} s{agree}; "
                   f"internal grid {grid['ramp']} points on the ramp ({sub}), "
                   f"{grid['constant']} at {v_mean[0]:.2f} m/s",
                   times["ramp", kernel, cpu], "the constant-speed batch (blocked scan)", peer,
                   2, f"numpy: one exact step map per car and distinct step (sixth-order "
                   f"Magnus, componentwise, ~0.2 us each), the loop over {grid['ramp'] - 1} "
                   f"steps and the order-6 quadrature of X, Y, each a pass over memory; of "
                   f"the numpy ramp's CPU: {made}, the loop and the rest {rest / total:.0%}; "
                   "the constant batch is one blocked scan (matrix products)",
                   unit_ms=False, kernel=accel.kernel_label(kernel))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    car = Vehicle.from_preset("chapter")
    road = roads.chapter_road_1()
    prof = speed_profile.limit(car, road, **LIMITS)
    duration = float(prof.time(road.length))
    v_mean = road.length / duration
    law = {"law": "inverse", "feedback": "lqr", "a_y_max": LIMITS["a_y_max"]}
    # the constant run is a timing reference: at the mean speed the tight arc needs
    # 5.1 m/s^2, so its road check is off
    along = follow_road(car, road, prof, **law)  # also warms the imports
    steady = follow_road(car, road, v_mean, check=False, **law)
    res_p, t_p = _timed_sweep(car, args, road=road, v_x=prof, **law)
    res_c, t_c = _timed_sweep(car, args, road=road, v_x=v_mean, check=False, **law)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{args.n} cars, {args.workers} worker(s), load average {load:.2f} on "
          f"{os.cpu_count()} cores; road 1, {road.length:g} m in {duration:.3f} s")
    print(f"limit profile ({prof.v_x.min():.2f} to {prof.v_x.max():.2f} m/s, "
          f"{prof.s.size} knots): {along.time.size} samples, sweep {t_p:.2f} s "
          f"({1e3 * t_p / args.n:.3f} ms/car)")
    print(f"constant {v_mean:.4f} m/s (the profile's mean): {steady.time.size} samples, "
          f"sweep {t_c:.2f} s ({1e3 * t_c / args.n:.3f} ms/car)")
    ratio = t_p / t_c
    print(f"ratio profile/constant: {ratio:.2f}x; goal <= 2x: "
          f"{'met' if ratio <= 2.0 else 'NOT met'}")
    for name, res in (("profile", res_p), ("constant", res_c)):
        e = res.column("max_cross_track_error")
        print(f"{name:9s} cross-track error [m]: worst {float(np.max(e))!r}, "
              f"p95 {float(np.percentile(e, 95))!r}")
    ramp = maneuvers.chapter_speed_ramp(car)
    mean = float(np.trapezoid(ramp.v_x, ramp.time) / (ramp.time[-1] - ramp.time[0]))
    held = Maneuver(ramp.time, np.full(ramp.time.size, mean), ramp.delta, name="held")
    _, t_s = _timed_sweep(car, args, study="simulate", maneuver=ramp)
    _, t_h = _timed_sweep(car, args, study="simulate", maneuver=held)
    print(f"sweep('simulate'), varying v_x ({ramp.name}): {t_s:.2f} s "
          f"({1e3 * t_s / args.n:.3f} ms/car); the same steer at a constant {mean:.2f} m/s: "
          f"{t_h:.2f} s; ratio {t_s / t_h:.2f}x (goal <= 2x; issue19_varying_batch: the kernel)")


if __name__ == "__main__":
    main()
