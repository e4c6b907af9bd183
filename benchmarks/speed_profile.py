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
digits. Then the varying-v_x batch of ``simulate`` (the chapter's speed ramp on
the same draw), the case whose per-car step matrices cost the most.

    python benchmarks/speed_profile.py [--n 10000] [--workers 2]
"""

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from lazyveh_ctrl import Vehicle, follow_road, maneuvers, roads, speed_profile, steering, sweep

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
    _, t_s = _timed_sweep(car, args, study="simulate", maneuver=ramp)
    print(f"simulate, varying v_x ({ramp.name}): {t_s:.2f} s ({1e3 * t_s / args.n:.3f} ms/car)")


if __name__ == "__main__":
    main()
