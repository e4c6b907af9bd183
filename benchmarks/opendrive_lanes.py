"""OpenDRIVE lane import on a long road: the batched refinement vs one piece at a time.

Run: python benchmarks/opendrive_lanes.py [--geometries 3000] [--repeat 2]

The road: ``--geometries`` plan-view pieces (line 20 m, spiral 20 m, arc 30 m,
spiral 20 m, repeated, turning left and right), written by
``Road.to_opendrive`` (one driving lane each way, 3.5 m). Every lane piece on
a spiral is a refined clothoid chain (an offset clothoid's curvature is not
linear). Prints, in CPU time (``time.process_time``, the least of
``--repeat`` interleaved rounds), the reference line's import, lane -1's
batched import (``opendrive._drive`` runs every piece's refinement round by
round, their lane curves in one call), and lane -1 with the pieces refined
one at a time (the pre-batch cost, the same code per piece); the ratios
measured in the same run, and that both lanes are the same pieces (bit for
bit) and the largest distance between them on 20,001 points.
"""

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from lazyveh_ctrl import opendrive
from lazyveh_ctrl.roads import Arc, Clothoid, Line, Road


def long_road(n: int) -> Road:
    segs, k = [], 0.01
    for i in range(n // 4):
        sign = 1.0 if i % 2 else -1.0
        segs += [Line(20.0), Clothoid(20.0, 0.0, sign * k), Arc(30.0, sign * k),
                 Clothoid(20.0, sign * k, 0.0)]
    return Road(tuple(segs), name=f"{n} geometries")


def one_at_a_time(tasks, lanes, drive=opendrive._drive):
    return [drive([task], lanes)[0] for task in tasks]


def cpu(fn):
    t0 = time.process_time()
    out = fn()
    return time.process_time() - t0, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--geometries", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        path = long_road(args.geometries).to_opendrive(Path(tmp) / "long.xodr")
        best = {"reference": np.inf, "batched": np.inf, "one at a time": np.inf}
        batched = alone = None
        for _ in range(args.repeat):
            t, _ = cpu(lambda: opendrive.read(path))
            best["reference"] = min(best["reference"], t)
            t, batched = cpu(lambda: opendrive.read(path, lane_id=-1))
            best["batched"] = min(best["batched"], t)
            drive, opendrive._drive = opendrive._drive, one_at_a_time
            try:
                t, alone = cpu(lambda: opendrive.read(path, lane_id=-1))
            finally:
                opendrive._drive = drive
            best["one at a time"] = min(best["one at a time"], t)
    print(f"lane import, {args.geometries} geometries ({len(batched.road.segments)} lane "
          f"pieces), CPU-s, least of {args.repeat}; load {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores")
    for name, t in best.items():
        print(f"  {name:<14} {t:8.3f} s  ({t / args.geometries * 1e3:.3f} ms per geometry)")
    print(f"  one at a time / batched:  {best['one at a time'] / best['batched']:.2f}x")
    print(f"  batched / reference line: {best['batched'] / best['reference']:.1f}x")
    same = (batched.road.segments == alone.road.segments and batched.pieces == alone.pieces)
    s = np.linspace(0.0, alone.road.length, 20001)
    dist = np.max(np.hypot(*(np.subtract(batched.road.position(s), alone.road.position(s)))))
    print(f"  the same pieces: {same}; largest distance {dist:.3g} m")
    return 0 if same and dist <= 1e-12 else 1


if __name__ == "__main__":
    sys.exit(main())
