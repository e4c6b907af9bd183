"""
Monte Carlo robustness on a Dask cluster
========================================

A seeded Monte Carlo of 200 cars on chapter road 2 at 22 m/s: the plant's
cornering stiffnesses vary by +-20 %, its mass and yaw inertia by +-10 %,
while the controller (inverse feed-forward + LQR) keeps the nominal model.
The histogram shows the max cross-track error of each car.

The chunks of the sweep run on a local Dask cluster when ``dask.distributed``
is installed (``pip install lazyveh-ctrl[dask]``), else serially; the records
are the same either way, since they depend on the seed only. Two chunks of
100 cars, one per worker.

``python monte_carlo_dask.py --threads`` runs the cluster's two workers as
threads of this process instead of two worker processes: the same scheduler,
tasks and records, without the seconds of CPU it takes to start two Python
processes that import the toolbox (the test suite runs the example so).

To run on a real Dask cluster, pass its executor::

    from dask.distributed import Client
    client = Client("tcp://scheduler:8786")
    res = sweep("follow", car, spread=spread, n=100_000, seed=1,
                executor=client.get_executor(), chunk_size=5000, road=road,
                v_x=22.0, law="inverse", feedback="lqr")

The workers need ``lazyveh-ctrl`` installed in the same version. Chunks of a
few thousand cars: each chunk pays about 0.7 CPU-s for the kernel's time loop
whatever its size (the tutorial "Robustness sweeps on a Dask cluster" has the
measured costs).
"""

import argparse

import matplotlib.pyplot as plt

from lazyveh_ctrl import Vehicle, roads, sweep

car = Vehicle.from_preset("chapter")
road = roads.chapter_road_2()
spread = {"cornering_stiffness_front": 0.2, "cornering_stiffness_rear": 0.2,
          "mass": 0.1, "yaw_inertia": 0.1}
study = {"road": road, "v_x": 22.0, "law": "inverse", "feedback": "lqr"}
n_cars, chunk_size = 200, 100

try:
    from dask.distributed import Client, LocalCluster
except ImportError:
    res = sweep("follow", car, spread=spread, n=n_cars, seed=1, chunk_size=chunk_size, **study)
    where = "serial"
else:
    if __name__ == "__main__":
        parser = argparse.ArgumentParser(description="Monte Carlo robustness on a Dask cluster")
        parser.add_argument("--threads", action="store_true",
                            help="workers as threads of this process, not processes")
        threads = parser.parse_args().threads
        # ":0": the dashboard on a free port, not the default 8787 (often taken).
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=not threads,
                          dashboard_address=":0") as cluster, Client(cluster) as client:
            res = sweep("follow", car, spread=spread, n=n_cars, seed=1, chunk_size=chunk_size,
                        executor=client.get_executor(), **study)
        where = "dask LocalCluster" + (" (threads)" if threads else "")

if __name__ == "__main__":
    err = res.column("max_cross_track_error")
    print(f"{len(res)} cars ({where}): max cross-track error mean "
          f"{res.summary['max_cross_track_error']['mean']:.4f} m, p95 "
          f"{res.summary['max_cross_track_error']['p95']:.4f} m, max {err.max():.4f} m")
    fig, ax = plt.subplots()
    ax.hist(1e3 * err, bins=25)
    ax.set_xlabel("max cross-track error [mm]")
    ax.set_ylabel("cars")
    ax.set_title("Monte Carlo on chapter road 2 at 22 m/s, inverse + LQR")
