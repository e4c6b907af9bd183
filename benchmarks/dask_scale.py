"""The Monte Carlo of robustness_dask.rst at scale: wall time, CPU and peak memory per worker.

Seeded Monte Carlo on chapter road 2 at 22 m/s, law "inverse" + LQR (the tutorial's
spread), through ``sweep`` on a Dask ``LocalCluster`` of ``--workers`` worker processes
(one thread each; Dask's nanny gives each one BLAS thread), in chunks of ``--chunk`` cars.
A fresh cluster for every run, so that each worker's peak resident memory
(``ru_maxrss``, read in the worker) is that run's; its resident memory before the run
(the imported toolbox) is printed beside it, and the memory of the records the client
holds (one dict of floats per car). Per run: the wall time (the nominal setup, the
scheduling and the records included), the CPU time of each worker (``getrusage`` in the
worker, before and after), the cost per car (wall time x workers / cars, and worker CPU /
cars). The largest run is
extrapolated linearly to ``--extrapolate`` cars (the per-car cost is flat once every worker
has chunks of the full size: the kernel's time loop costs ~0.7 s a chunk whatever its size).

    python benchmarks/dask_scale.py [--n 10000,100000] [--workers 1,2] [--chunk 5000]
"""

import argparse
import os
import resource
import sys
import time

from lazyveh_ctrl import Vehicle, follow_road, roads, steering, sweep

SPREAD = {"cornering_stiffness_front": 0.2, "cornering_stiffness_rear": 0.2, "mass": 0.1,
          "yaw_inertia": 0.1}


def _rss():
    """Resident memory of this process now [MiB] (Linux)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _usage():
    """Worker-side: CPU time [s] and resident memory now and at its peak [MiB]."""
    use = resource.getrusage(resource.RUSAGE_SELF)
    return use.ru_utime + use.ru_stime, _rss(), use.ru_maxrss / 2**10


def _records_mib(records):
    """Memory of the records [MiB]: the dicts and their float values (the keys are shared)."""
    return sum(sys.getsizeof(r) + sum(sys.getsizeof(v) for v in r.values())
               for r in records) / 2**20


def run(n, workers, chunk, seed=1):
    """One sweep of ``n`` cars on a fresh cluster of ``workers``; a dict of measurements."""
    from dask.distributed import Client, LocalCluster

    car, road = Vehicle.from_preset("chapter"), roads.chapter_road_2()
    kw = {"road": road, "v_x": 22.0, "law": "inverse", "feedback": "lqr"}
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        client.run(lambda: follow_road(car, road, 22.0, law="inverse", feedback="lqr"))
        before = client.run(_usage)
        steering.clear_caches()  # the nominal setup is part of the timed run
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        res = sweep("follow", car, spread=SPREAD, n=n, seed=seed, chunk_size=chunk,
                    executor=client.get_executor(), **kw)
        wall = time.perf_counter() - t0
        after = client.run(_usage)
    cpu = [after[w][0] - before[w][0] for w in after]
    return {"n": n, "workers": workers, "chunk": chunk, "wall": wall, "load": load,
            "cpu": cpu, "rss_before": [before[w][1] for w in before],
            "peak": [after[w][2] for w in after], "records": len(res),
            "client_records": _records_mib(res.records),
            "worst": float(res.summary["max_cross_track_error"]["max"])}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="10000,100000")
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--chunk", type=int, default=5000)
    ap.add_argument("--extrapolate", type=int, default=1_000_000)
    args = ap.parse_args(argv)
    sizes = [int(x) for x in args.n.split(",")]
    print(f"Monte Carlo, road 2, 22 m/s, inverse + LQR; Dask LocalCluster, chunks of "
          f"{args.chunk}; {os.cpu_count()} cores")
    print(f"{'workers':>7} {'cars':>8} {'wall [s]':>9} {'ms/car x workers':>17} "
          f"{'worker CPU [s]':>16} {'CPU ms/car':>10} {'worker RSS start/peak [MiB]':>28} "
          f"{'records [MiB]':>13} {'load':>5}")
    largest = {}
    for workers in (int(x) for x in args.workers.split(",")):
        for n in sizes:
            r = run(n, workers, args.chunk)
            per_car = 1e3 * r["wall"] * workers / n
            cpu_car = 1e3 * sum(r["cpu"]) / n
            rss = ", ".join(f"{a:.0f}/{b:.0f}" for a, b in zip(r["rss_before"], r["peak"],
                                                                strict=True))
            print(f"{workers:7d} {n:8d} {r['wall']:9.2f} {per_car:17.3f} "
                  f"{', '.join(f'{c:.1f}' for c in r['cpu']):>16} {cpu_car:10.3f} {rss:>28} "
                  f"{r['client_records']:13.0f} {r['load']:5.2f}", flush=True)
            largest[workers] = r
    for workers, r in largest.items():
        scale = args.extrapolate / r["n"]
        print(f"extrapolated from {r['n']:,} to {args.extrapolate:,} cars on {workers} "
              f"worker(s): wall {r['wall'] * scale:.0f} s, worker CPU "
              f"{sum(r['cpu']) * scale:.0f} s; worker peak memory as measured (a worker holds "
              f"one chunk at a time); the client's records ~{r['client_records'] * scale:.0f} "
              "MiB (one dict per car)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
