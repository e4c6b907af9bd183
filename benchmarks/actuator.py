"""What the steering actuator costs on the closed-loop kernel, against the ideal actuator.

Chapter road 2 at 22 m/s, inverse + LQR, the closed-loop kernel alone (its setup made
beforehand): the ideal actuator (the gain on the path errors), and ``T_d = 0.2 s, tau_s =
0.1 s`` with the LQR designed on the plant with the actuator (the lag state, the delay read
from the command history, the controller's model of the actuator: two more states). One
car (Python floats, ``simulate_closed_loop``) and a batch of ``--n`` cars (numpy rows,
``closed_loop_metrics``). CPU time (``time.process_time``), best of ``--repeat``, the two
measured alternately in the same run; the ratio is the actuator's over the ideal one.

    python benchmarks/actuator.py [--n 100] [--repeat 3]
"""

import argparse
import os
import time

import numpy as np

from lazyveh_ctrl import Vehicle, roads
from lazyveh_ctrl.actuator import Actuator
from lazyveh_ctrl.core import closedloop
from lazyveh_ctrl.follow import FollowOptions, prepare_follow


def _best(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100, help="cars of the batch (default 100)")
    ap.add_argument("--repeat", type=int, default=3, help="best of (default 3)")
    args = ap.parse_args(argv)
    car = Vehicle.from_preset("chapter")
    road = roads.chapter_road_2()
    rng = np.random.default_rng(2026)
    params = car.params * (1 + 0.1 * rng.standard_normal((args.n, 6)) * [0, 0, 0, 0, 1, 1])
    setups = {
        "ideal": prepare_follow(car, road, 22.0, FollowOptions(law="inverse", feedback="lqr")),
        "T_d 0.2 s, tau_s 0.1 s": prepare_follow(
            car, road, 22.0, FollowOptions(law="inverse", feedback="lqr",
                                           actuator=Actuator(T_d=0.2, tau_s=0.1))),
    }
    rows = {}
    for name, s in setups.items():
        x1, xn = s.initial_errors(car.params[None]), s.initial_errors(params)
        one = _best(lambda s=s, x=x1: closedloop.simulate_closed_loop(s.kernel, car.params,
                                                                        x[0]), args.repeat)
        many = _best(lambda s=s, x=xn: closedloop.closed_loop_metrics(s.kernel, params, x),
                     args.repeat)
        rows[name] = (one, many, s.kernel.substeps, s.timepts.size)
    print(f"closed-loop kernel, chapter road 2 at 22 m/s, inverse + LQR "
          f"(load {os.getloadavg()[0]:.1f})")
    print(f"{'actuator':24s} {'one car [CPU-s]':>16s} {f'{args.n} cars [CPU-s]':>16s} "
          f"{'substeps':>8s} {'samples':>8s}")
    for name, (one, many, m, n_t) in rows.items():
        print(f"{name:24s} {one:16.3f} {many:16.3f} {m:8d} {n_t:8d}")
    (o0, m0, _, _), (o1, m1, _, _) = rows.values()
    print(f"ratio (actuator / ideal): one car {o1 / o0:.2f}x, {args.n} cars {m1 / m0:.2f}x")


if __name__ == "__main__":
    main()
