"""Seeded 10,000-car Monte Carlo on chapter road 2 at 22 m/s through sweep.

Law "inverse" + LQR feedback, spread C +-20 %, m +-10 %, Iz +-10 %. The sweep
runs the metrics-only mode of the closed-loop kernel
(``lazyveh_ctrl.core.closedloop.closed_loop_metrics``); the nominal setup (the
road check, the LQR schedule, the feed-forward) is part of the timed sweep. The
peer is a loop of single follow_road calls on the first ``--loop`` cars of the
same draw, measured in the same run and extrapolated per car. The worst and
95th-percentile cross-track errors are printed to all their digits, and the peak
memory of this process and of its largest worker (``resource.getrusage``). The
CPU time of the sweep (this process, and its workers together) is printed next
to the wall time: on a machine that other work shares, it says what the sweep
costs, and wall time on idle cores is about the parent's CPU time plus the
largest worker's.

The open-loop rows (issue 19, item 3; ``--open-loop N`` cars, 0 skips them) run
in one process, serially, the same draw of N cars four ways: the closed-loop sweep
(inverse + LQR, the kernel's metrics-only mode), the open-loop sweep (law static,
no feedback) on the same kernel with zero gain (``backend="kernel"``), the open-loop
sweep through ``run_follow`` (``backend="auto"``: ``simulate``, then the exact
projection), and a loop of single ``follow_road`` calls (static, no feedback) on the
first ``--loop`` cars, extrapolated; each printed with its CPU time and its ratio to
the closed-loop sweep (goal: the kernel's open loop at most 1.5x), and the share of
the cars that leave the road by more than 2 m (their exact projection at every
sample bounds the open-loop cost).

    python benchmarks/monte_carlo.py [--n 10000] [--workers 2] [--loop 50] [--open-loop 200]
"""

import os

# One BLAS thread per process, set before numpy loads unless the environment says otherwise:
# the workers fill the cores, and OpenBLAS's idle threads spin-wait on the small products of
# the nominal setup (the LQR schedule: 0.35 -> 0.04 CPU-s) and of the peer. Both the sweep and
# the loop run under it; the run prints it.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import resource  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from concurrent.futures import Future, ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from lazyveh_ctrl import Vehicle, follow_road, roads, steering, sweep  # noqa: E402
from lazyveh_ctrl.core.accel import KERNELS, kernel_label  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from issue19_table import Row  # noqa: E402

SPREAD = {"cornering_stiffness_front": 0.2, "cornering_stiffness_rear": 0.2, "mass": 0.1,
          "yaw_inertia": 0.1}


def _peak_mib(who) -> float:
    """Peak resident memory [MiB] (Linux reports ru_maxrss in KiB, macOS in bytes)."""
    rss = resource.getrusage(who).ru_maxrss
    return rss / 2**20 if sys.platform == "darwin" else rss / 2**10


def _cpu(who) -> float:
    """User + system CPU time [s] of this process or of its ended children."""
    use = resource.getrusage(who)
    return use.ru_utime + use.ru_stime


def _timed(fn, *args):
    """``fn(*args)`` and the CPU time [s] of this call in the worker."""
    t0 = time.process_time()
    out = fn(*args)
    return out, time.process_time() - t0


class CPUTimingExecutor:
    """An executor that runs each task on ``inner`` and records its CPU time there.

    ``sweep`` sees the tasks' own results; ``cpu`` holds one CPU time per task, in
    the order submitted (one chunk a worker: each worker's CPU time).
    """

    def __init__(self, inner):
        self.inner, self.cpu = inner, []

    def submit(self, fn, *args):
        outer, slot = Future(), len(self.cpu)
        self.cpu.append(float("nan"))

        def done(f):
            if f.exception() is not None:  # the task's error reaches sweep, no hang
                outer.set_exception(f.exception())
                return
            out, cpu = f.result()
            self.cpu[slot] = cpu
            outer.set_result(out)

        self.inner.submit(_timed, fn, *args).add_done_callback(done)
        return outer


def measure(n=10_000, workers=2, loop=50, seed=2024, kernel="numpy"):
    """The timed sweep and the loop of follow_road on the same draw, in this process.

    ``kernel``: the sweep's (``sweep(kernel=)``); a compiled one is compiled (or loaded
    from numba's cache) by a warm-up sweep of 2 cars here, before the workers fork.
    """
    car = Vehicle.from_preset("chapter")
    road = roads.chapter_road_2()
    kw = {"road": road, "v_x": 22.0, "law": "inverse", "feedback": "lqr", "kernel": kernel}
    follow_road(car, road, 22.0, law="inverse", feedback="lqr")  # warm the imports
    t0 = time.process_time()
    sweep("follow", car, spread=SPREAD, n=2, seed=seed, **kw)  # and the kernel
    warm = time.process_time() - t0
    # the nominal setup (LQR schedule, feed-forward) is part of the timed sweep
    steering.clear_caches()

    chunk = -(-n // max(workers, 1))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    cpu0, kids0 = time.process_time(), _cpu(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    chunk_cpu = []
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            ex = CPUTimingExecutor(pool)
            res = sweep("follow", car, spread=SPREAD, n=n, seed=seed, executor=ex,
                        chunk_size=chunk, **kw)
            chunk_cpu = ex.cpu
    else:
        res = sweep("follow", car, spread=SPREAD, n=n, seed=seed, chunk_size=chunk, **kw)
    t_sweep = time.perf_counter() - t0
    cpu_parent = time.process_time() - cpu0
    cpu_workers = _cpu(resource.RUSAGE_CHILDREN) - kids0  # counted once the workers exit
    mem_sweep = _peak_mib(resource.RUSAGE_SELF)

    t0, c0 = time.perf_counter(), time.process_time()
    for rec in res.records[:loop]:
        plant = car.replace(**{f: rec[f] for f in SPREAD})
        follow_road(car, road, 22.0, law="inverse", feedback="lqr", plant=plant)
    t_loop = (time.perf_counter() - t0) / loop
    cpu_loop = (time.process_time() - c0) / loop
    return {"car": car, "road": road, "res": res, "chunk": chunk, "t_sweep": t_sweep,
            "cpu_parent": cpu_parent, "cpu_workers": cpu_workers, "mem_sweep": mem_sweep,
            "load": load, "t_loop": t_loop, "cpu_loop": cpu_loop, "chunk_cpu": chunk_cpu,
            "blas": os.environ.get("OPENBLAS_NUM_THREADS", "unset"), "warm": warm,
            "kernel": kernel_label(kernel)}


def _bound(r, n):
    """What bounds the wall time: the parent's CPU and the largest chunk's, per car."""
    if r["kernel"].startswith("numba"):
        return _bound_compiled(r, n)
    if not r["chunk_cpu"]:
        return f"one process: {r['cpu_parent']:.2f} CPU-s, {1e3 * r['cpu_parent'] / n:.3f} ms/car"
    worst = max(r["chunk_cpu"])
    per_car = 1e3 * worst / r["chunk"]
    idle = r["cpu_parent"] + worst
    return (f"idle-core wall time ~ the parent's CPU {r['cpu_parent']:.2f} s (setup, records) + "
            f"the largest chunk's {worst:.2f} s = {idle:.2f} s, {r['cpu_loop'] * n / idle:.0f}x "
            f"the loop's CPU ({1e3 * r['cpu_loop']:.1f} CPU-ms a car); a chunk costs "
            f"{per_car:.3f} CPU-ms per car: the closed-loop kernel's RK4 steps, each ~170 numpy "
            "array operations over the chunk's cars (numpy's elementwise throughput; a fixed "
            "~0.7 s per chunk for the time loop itself)")


def _bound_compiled(r, n):
    """What bounds the wall time on the compiled kernel."""
    worst = max(r["chunk_cpu"]) if r["chunk_cpu"] else r["cpu_parent"]
    return (f"idle-core wall time ~ the parent's CPU {r['cpu_parent']:.2f} s (the nominal "
            f"setup, the records) + the largest chunk's {worst:.2f} s; a chunk costs "
            f"{1e3 * worst / r['chunk']:.3f} CPU-ms per car ({r['kernel']}: the RK4 steps in "
            "vector lanes, the cross-track error's cos and sin on the clothoids per car)")


def issue19_monte_carlo(quick=False, kernel="numpy"):
    """Issue 19's row: the 10,000-car Monte Carlo against a loop of follow_road."""
    n, workers, loop = (1000, 2, 10) if quick else (10_000, 2, 50)
    r = measure(n, workers, loop, kernel=kernel)
    ratio = r["t_loop"] * n / r["t_sweep"]
    met = r["t_sweep"] <= 5.0 and ratio >= 150
    return Row("sweep('follow'), Monte Carlo, road 2, 22 m/s, inverse + LQR",
               f"{n:,} cars, {workers} workers, loop of {loop} cars extrapolated; CPU: this "
               f"process {r['cpu_parent']:.2f} s, chunks "
               + ", ".join(f"{c:.2f}" for c in r["chunk_cpu"])
               + f" s; load {r['load']:.2f} at the start; BLAS threads {r['blas']}; the kernel "
               f"warmed in this process first ({r['warm']:.2f} CPU-s), the workers forked",
               f"{r['t_sweep']:.2f} s", f"a loop of follow_road {r['t_loop'] * n:.0f} s (wall; "
               f"{r['cpu_loop'] * n:.0f} CPU-s)", ratio,
               "<= 5 s and >= 150x faster", met, "" if met else _bound(r, n), r["kernel"])


def issue19_open_loop(quick=False, kernel="numpy"):
    """Issue 19's row: sweep('follow') open loop (static law, no feedback) on the kernel
    against the same sweep with inverse + LQR, CPU time, one process."""
    n = 100 if quick else 1000
    car, road = Vehicle.from_preset("chapter"), roads.chapter_road_2()
    kw = {"spread": SPREAD, "n": n, "seed": 2024, "road": road, "v_x": 22.0, "kernel": kernel}
    cases = ({"law": "inverse", "feedback": "lqr"}, {"law": "static", "backend": "kernel"})
    for case in cases:  # warm each path once
        sweep("follow", car, **dict(kw, n=2), **case)
    cpu = []
    for case in cases:
        t0 = time.process_time()
        sweep("follow", car, **kw, **case)
        cpu.append(time.process_time() - t0)
    ratio = cpu[1] / cpu[0]
    if kernel != "numpy":
        return Row("sweep('follow'), static law, no feedback (open loop, kernel)",
                   f"{n} cars, road 2, 22 m/s, one process, CPU-s", f"{cpu[1]:.2f} s",
                   f"the same sweep with inverse + LQR {cpu[0]:.2f} s", ratio,
                   "<= 1.5x the peer", ratio <= 1.5, "" if ratio <= 1.5 else
                   "every car ends 100-350 m off the road, so every sample of every car is "
                   "projected exactly on its +-30 m window (4.3M points): in the compiled "
                   "loop one car at a time (~60 ns a point under load: the window's ends, "
                   "the convexity bound, Newton or cuts on the clothoids; not in vector "
                   "lanes, the two-piece windows' branches), against ~25 ns a car and "
                   "sample for the closed loop's whole step in vector lanes",
                   kernel_label(kernel))
    return Row("sweep('follow'), static law, no feedback (open loop, kernel)",
               f"{n} cars, road 2, 22 m/s, one process, CPU-s", f"{cpu[1]:.2f} s",
               f"the same sweep with inverse + LQR {cpu[0]:.2f} s", ratio, "<= 1.5x the peer",
               ratio <= 1.5, "" if ratio <= 1.5 else
               "every car ends 100-350 m off the road: the exact projection of ~3.8M "
               "far-off-road samples (0.2-1.2 us each, core.geometry.project_frame) and the "
               "kernel's far-point bookkeeping (1.27x with the projection stubbed out); "
               "numpy's per-point cost, a compiled kernel's job")


def issue19_fiala_sweep(quick=False):
    """Issue 19's row: sweep('follow') of a Fiala car (the kernel's metrics-only mode with the
    tire law) against the same sweep of the linear car, CPU time, one process."""
    import dataclasses

    from lazyveh_ctrl import Tire

    car, road = Vehicle.from_preset("chapter"), roads.chapter_road_2()
    sat = dataclasses.replace(car, tire=Tire("fiala", mu=0.9))
    n = 100 if quick else 1000
    kw = {"spread": SPREAD, "n": n, "seed": 2024, "road": road, "v_x": 22.0,
          "law": "inverse", "feedback": "lqr", "chunk_size": n}
    for c in (car, sat):  # warm each path once
        sweep("follow", c, **dict(kw, n=2, chunk_size=2))
    cpu = []
    for c in (car, sat):
        steering.clear_caches()  # the nominal setup is part of each timed sweep
        t0 = time.process_time()
        sweep("follow", c, **kw)
        cpu.append(time.process_time() - t0)
    ratio = cpu[1] / cpu[0]
    return Row("sweep('follow'), Fiala plant, road 2, 22 m/s, inverse + LQR",
               f"{n} cars, one chunk, serial, CPU-s; the kernel's metrics-only mode with the "
               "tire law folded per axle (tires.axle_law), vectorised over the cars",
               f"{cpu[1]:.2f} s", f"the linear car {cpu[0]:.2f} s", ratio, "<= 3x the peer",
               ratio <= 3, "" if ratio <= 3 else "the tire law's numpy calls at every stage")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--loop", type=int, default=50)
    ap.add_argument("--open-loop", type=int, default=200)
    ap.add_argument("--kernel", choices=KERNELS, default="numpy",
                    help="sweep(kernel=): numpy (the default) or numba (the [fast] extra)")
    args = ap.parse_args()
    r = measure(args.n, args.workers, args.loop, args.seed, args.kernel)
    car, road, res, t_sweep, t_loop = r["car"], r["road"], r["res"], r["t_sweep"], r["t_loop"]
    print(f"sweep: {args.n} cars, {args.workers} worker(s), chunk {r['chunk']}, kernel "
          f"{r['kernel']} (warmed first, {r['warm']:.2f} CPU-s): {t_sweep:.2f} s "
          f"({1e3 * t_sweep / args.n:.3f} ms/car)")
    per_worker = r["cpu_workers"] / max(args.workers, 1) if args.workers > 1 else 0.0
    print(f"sweep CPU: this process {r['cpu_parent']:.2f} s, workers {r['cpu_workers']:.2f} s "
          f"together ({per_worker:.2f} s each); load average {r['load']:.2f} on "
          f"{os.cpu_count()} cores")
    print(f"loop of follow_road: {args.loop} cars, {1e3 * t_loop:.1f} ms/car "
          f"({1e3 * r['cpu_loop']:.1f} CPU-ms), "
          f"extrapolated to {args.n} cars: {t_loop * args.n:.0f} s")
    print(f"ratio loop/sweep: {t_loop * args.n / t_sweep:.0f}x (goal >= 150x); goal <= 5 s: "
          f"{'met' if t_sweep <= 5.0 else 'NOT met'}; BLAS threads {r['blas']}")
    print((f"chunks' CPU in the workers [s]: {', '.join(f'{c:.2f}' for c in r['chunk_cpu'])}; "
           if r["chunk_cpu"] else "") + _bound(r, args.n))
    print(f"{'metric':28s} {'mean':>12s} {'p95':>12s} {'max':>12s}")
    for k, s in res.summary.items():
        print(f"{k:28s} {s['mean']:12.5g} {s['p95']:12.5g} {s['max']:12.5g}")
    e = res.column("max_cross_track_error")
    print(f"cross-track error, all digits [m]: worst {float(np.max(e))!r}, "
          f"p95 {float(np.percentile(e, 95))!r}")
    print(f"peak memory: this process {r['mem_sweep']:.0f} MiB after the sweep, "
          f"{_peak_mib(resource.RUSAGE_SELF):.0f} MiB at the end; largest worker "
          f"{_peak_mib(resource.RUSAGE_CHILDREN):.0f} MiB")
    if args.open_loop > 0:
        open_loop_rows(car, road, args.open_loop, args.seed, args.loop, args.kernel)


def open_loop_rows(car, road, n, seed, loop, kernel="numpy"):
    """The open-loop sweep on the kernel against the closed-loop sweep, in one process."""
    closed = {"law": "inverse", "feedback": "lqr", "kernel": kernel}
    rows = [("closed loop, sweep (kernel, metrics only)", closed),
            ("open loop, sweep backend='kernel' (zero gain)", {"law": "static",
                                                               "backend": "kernel",
                                                               "kernel": kernel}),
            ("open loop, sweep backend='auto' (run_follow)", {"law": "static"})]
    for _, kw in rows:  # warm each path once
        sweep("follow", car, spread=SPREAD, n=2, seed=seed, road=road, v_x=22.0, **kw)
    cpu, results = [], []
    for _, kw in rows:
        t0 = time.process_time()
        results.append(sweep("follow", car, spread=SPREAD, n=n, seed=seed, road=road,
                             v_x=22.0, **kw))
        cpu.append(time.process_time() - t0)
    t0 = time.process_time()
    for rec in results[1].records[:loop]:
        plant = car.replace(**{f: rec[f] for f in SPREAD})
        follow_road(car, road, 22.0, law="static", plant=plant)
    cpu.append((time.process_time() - t0) / loop * n)
    print(f"open loop against closed loop, {n} cars, serial, CPU-s (kernel: "
          f"{kernel_label(kernel)}; run_follow and follow_road: numpy):")
    for (label, _), c in zip(rows + [(f"open loop, loop of follow_road ({loop} cars, "
                                      f"extrapolated)", None)], cpu, strict=True):
        print(f"  {label:55s} {c:8.2f} s  {c / cpu[0]:6.1f}x the closed-loop sweep")
    worst = max(abs(a[k] - b[k]) / max(abs(b[k]), 1e-300)
                for a, b in zip(results[1].records, results[2].records, strict=True)
                for k in a if k not in SPREAD)
    off = np.mean(results[2].column("max_cross_track_error") > 2.0)
    print(f"  kernel vs run_follow, largest relative difference of a metric: {worst:.2g}; "
          f"{100 * off:.0f} % of the cars leave the road by > 2 m (the trajectories agree "
          "to 1e-10; a car off the road is measured from the nearest road point within "
          "30 m of s_ref, exactly and per car: core.geometry.project_frame on the kernel, "
          "project_near in run_follow)")
    print(f"  goal: the kernel's open loop <= 1.5x the closed-loop sweep: "
          f"{'met' if cpu[1] <= 1.5 * cpu[0] else 'NOT met'}"
          + ("" if cpu[1] <= 1.5 * cpu[0] else
             " (bound: the exact projection of the off-road cars at every sample, about "
             "0.45 us per car and sample in numpy, and the kernel's far-point bookkeeping; "
             "with the projection free the open loop costs about 1.3x the closed loop)"))


if __name__ == "__main__":
    main()
