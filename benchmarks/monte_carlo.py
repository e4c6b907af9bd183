"""Seeded 10,000-car Monte Carlo on chapter road 2 at 22 m/s through sweep.

Law "inverse" + LQR feedback, spread C +-20 %, m +-10 %, Iz +-10 %. The peer
is a loop of single follow_road calls on the first ``--loop`` cars of the same
draw, measured in the same run and extrapolated per car.

    python benchmarks/monte_carlo.py [--n 10000] [--workers 2] [--loop 50]
"""

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor

from lazyveh_ctrl import Vehicle, follow_road, roads, steering, sweep

SPREAD = {"cornering_stiffness_front": 0.2, "cornering_stiffness_rear": 0.2, "mass": 0.1,
          "yaw_inertia": 0.1}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--loop", type=int, default=50)
    args = ap.parse_args()
    car = Vehicle.from_preset("chapter")
    road = roads.chapter_road_2()
    kw = {"road": road, "v_x": 22.0, "law": "inverse", "feedback": "lqr"}
    follow_road(car, road, 22.0, law="inverse", feedback="lqr")  # warm the imports, sympy model
    # the nominal setup (LQR schedule, feed-forward) is part of the timed sweep
    steering._lqr_schedule_cached.cache_clear()
    steering._feedforward_cached.cache_clear()

    chunk = -(-args.n // max(args.workers, 1))
    t0 = time.perf_counter()
    if args.workers > 1:
        with ProcessPoolExecutor(max_workers=args.workers) as ex:
            res = sweep("follow", car, spread=SPREAD, n=args.n, seed=args.seed,
                        executor=ex, chunk_size=chunk, **kw)
    else:
        res = sweep("follow", car, spread=SPREAD, n=args.n, seed=args.seed, chunk_size=chunk,
                    **kw)
    t_sweep = time.perf_counter() - t0

    t0 = time.perf_counter()
    for rec in res.records[:args.loop]:
        plant = car.replace(**{f: rec[f] for f in SPREAD})
        follow_road(car, road, 22.0, law="inverse", feedback="lqr", plant=plant)
    t_loop = (time.perf_counter() - t0) / args.loop

    print(f"sweep: {args.n} cars, {args.workers} worker(s), chunk {chunk}: {t_sweep:.2f} s "
          f"({1e3 * t_sweep / args.n:.3f} ms/car)")
    print(f"loop of follow_road: {args.loop} cars, {1e3 * t_loop:.1f} ms/car, "
          f"extrapolated to {args.n} cars: {t_loop * args.n:.0f} s")
    print(f"ratio loop/sweep: {t_loop * args.n / t_sweep:.0f}x; goal <= 5 s: "
          f"{'met' if t_sweep <= 5.0 else 'NOT met'}")
    print(f"{'metric':28s} {'mean':>12s} {'p95':>12s} {'max':>12s}")
    for k, s in res.summary.items():
        print(f"{k:28s} {s['mean']:12.5g} {s['p95']:12.5g} {s['max']:12.5g}")


if __name__ == "__main__":
    main()
