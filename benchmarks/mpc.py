"""The constrained MPC (issue 23): solve times at N = 50 and the constraint-binding goals.

Rows (each with its peer, inverse + LQR on the fast closed-loop kernel, in the same run):

1. chapter road 1 at 18 m/s (at 22 it is infeasible) and road 2 at 22 m/s, the chapter
   car and the worn plant (C1 x 1.2, C2 x 0.8), ``inverse`` + MPC (N = ``--horizon``,
   dt = ``--dt``): the max cross-track error against inverse + LQR (goal: at most
   1.2 x + 1 mm where nothing binds), and the OSQP solve time per step (wall, update +
   warm start + solve: median, p99, max; goal median <= 1 ms, p99 <= 5 ms at N = 50),
   iterations, steps not converged;
2. the ``lane-change`` road at 15 m/s with the steer rate limited to 5 deg/s (binding:
   inverse + LQR asks for about 12), ``check=False``: the max cross-track error of both
   (goal: MPC at most half), the largest steer rate against the limit.

    python benchmarks/mpc.py [--horizon 50] [--dt 0.05]

Not here yet: the peer ``ct.create_mpc_iosystem`` on the same QP at N = 20.
"""

import argparse
import os
import time
import warnings

import numpy as np

from lazyveh_ctrl import Vehicle, follow_road, roads
from lazyveh_ctrl.mpc import MPCOptions

CAR = Vehicle.from_preset("chapter")
WORN = CAR.replace(cornering_stiffness_front=1.2 * CAR.cornering_stiffness_front,
                   cornering_stiffness_rear=0.8 * CAR.cornering_stiffness_rear)


def _row(name, mpc, lqr, cpu):
    rep = mpc.mpc
    print(f"{name:34s} MPC {mpc.max_cross_track_error * 1e3:8.2f} mm  LQR "
          f"{lqr.max_cross_track_error * 1e3:9.2f} mm  ratio "
          f"{mpc.max_cross_track_error / lqr.max_cross_track_error:6.2f}  solve median "
          f"{rep.median * 1e3:.3f} p99 {rep.p99 * 1e3:.3f} max {rep.max * 1e3:.3f} ms  iter "
          f"median {np.median(rep.iterations):.0f} max {rep.iterations.max()}  not converged "
          f"{len(rep.fallbacks)}/{rep.solve_times.size}  slack {len(rep.slack)}  "
          f"run {cpu:.2f} CPU-s")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizon", type=int, default=50)
    ap.add_argument("--dt", type=float, default=0.05)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", DeprecationWarning)
    opts = MPCOptions(horizon=args.horizon, dt=args.dt)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; N = "
          f"{opts.horizon}, dt = {opts.dt:g} s")
    for road, v in ((roads.chapter_road_1(), 18.0), (roads.chapter_road_2(), 22.0)):
        for plant, tag in ((CAR, "model"), (WORN, "worn")):
            t0 = time.process_time()
            mpc = follow_road(CAR, road, v, law="inverse", feedback="mpc", mpc=opts,
                              plant=plant)
            cpu = time.process_time() - t0
            lqr = follow_road(CAR, road, v, law="inverse", feedback="lqr", plant=plant)
            _row(f"{road.name} {v:g} m/s {tag}", mpc, lqr, cpu)
    rate = np.deg2rad(5.0)
    road = roads.Road.from_preset("lane-change")
    t0 = time.process_time()
    mpc = follow_road(CAR, road, 15.0, law="inverse", feedback="mpc", mpc=opts,
                      delta_rate_max=rate, check=False)
    cpu = time.process_time() - t0
    lqr = follow_road(CAR, road, 15.0, law="inverse", feedback="lqr", delta_rate_max=rate,
                      check=False)
    _row("lane-change 15 m/s, 5 deg/s", mpc, lqr, cpu)
    print(f"  largest steer rate / limit: MPC {mpc.max_delta_rate / rate:.12f}, LQR "
          f"{lqr.max_delta_rate / rate:.12f} (its actuator: {lqr.actuator_limits}); "
          f"not converged at t = {[round(t, 2) for t, _ in mpc.mpc.fallbacks]}")


if __name__ == "__main__":
    main()
