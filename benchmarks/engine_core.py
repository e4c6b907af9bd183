"""Benchmark of core.integrate.simulate_path against its peers, measured in the same run.

Peers: scipy solve_ivp (DOP853, rtol = atol = 1e-12, max_step 0.05 s, split at the input
breakpoints; also the accuracy reference) and python-control input_output_response.
The batch runs report the best wall time of ``--repeat`` runs (the machine is shared) and
the CPU time (user + system) of that run; the first touch of the 1.4 GB result of a
10,000-car run alone can take seconds of system time on a virtual machine.
Run:  /work/venv/bin/python benchmarks/engine_core.py [--batch 10000] [--repeat 3]
"""

import argparse
import resource
import sys
import time
from pathlib import Path

import control as ct
import numpy as np

from lazyveh_ctrl.core.integrate import simulate_path
from lazyveh_ctrl.core.model import state_matrices

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from reference import global_frame_rhs, piecewise_dop853  # noqa: E402 - the tests' own

CHAPTER = np.array([1000.0, 1.0, 1.5, 1650.0, 60000.0, 60000.0])


def maneuvers(dt=0.01):
    t = np.round(np.arange(0.0, 35.0 + dt / 2, dt), 10)
    yield "steer ramp 0->2.7 deg at 1 deg/s, 20 m/s", t, np.full(t.size, 20.0), \
        np.deg2rad(np.clip(t - 1.0, 0.0, 2.7))
    yield "v_x 10->25->10 m/s at 7.5 m/s^2, 2 deg", t, \
        np.interp(t, [0, 5, 7, 20, 22, 35], [10, 10, 25, 25, 10, 10]), np.full(t.size, 0.035)


def ioresp(p, t, v_x, delta, x0):
    def update(tt, x, u, params):
        return global_frame_rhs(*state_matrices(p, u[0]), u[0], u[1], x)
    plant = ct.nlsys(update, None, inputs=["v_x", "delta"], states=5, outputs=5)
    return ct.input_output_response(plant, t, [v_x, delta], x0).states


def best_of(repeat, fun, *args):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        out = fun(*args)
        times.append(time.perf_counter() - start)
    return min(times), out


def cpu_time():
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def best_batch(repeat, *args):
    """Best wall time of ``repeat`` runs, the CPU time of that run and its result's finiteness."""
    best = (np.inf, np.nan, False)
    for _ in range(repeat):
        cpu, start = cpu_time(), time.perf_counter()
        out = simulate_path(*args)
        wall, cpu = time.perf_counter() - start, cpu_time() - cpu
        if wall < best[0]:
            best = (wall, cpu, bool(np.isfinite(out).all()))
        del out
    return best


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=3,
                        help="batch runs at constant v_x (the speed-ramp batch runs once)")
    args = parser.parse_args()
    x0 = np.zeros(5)
    for name, t, v_x, delta in maneuvers():
        t_fast, fast = best_of(20, simulate_path, CHAPTER, t, v_x, delta, x0)
        t_ref, ref = best_of(1, piecewise_dop853, CHAPTER, t, v_x, delta, x0)
        t_ct, _ = best_of(1, ioresp, CHAPTER, t, v_x, delta, x0)
        err = np.abs(fast[0] - ref).max(axis=1)
        print(f"{name}  ({t.size} points, dt = 0.01 s)")
        print(f"  simulate_path {t_fast * 1e3:8.2f} ms")
        print(f"  solve_ivp DOP853 1e-12 {t_ref * 1e3:8.1f} ms   ratio {t_ref / t_fast:7.0f}x")
        print(f"  ct.input_output_response {t_ct * 1e3:8.1f} ms   ratio {t_ct / t_fast:7.0f}x")
        print(f"  max |error| vs DOP853: v_y {err[0]:.1e} m/s, r {err[1]:.1e} rad/s, "
              f"X {err[2]:.1e} m, Y {err[3]:.1e} m, psi {err[4]:.1e} rad")
    rng = np.random.default_rng(0)
    params = CHAPTER * rng.uniform(0.8, 1.2, (args.batch, 6))
    for i, (name, t, v_x, delta) in enumerate(maneuvers()):
        simulate_path(params[:200], t, v_x, delta, x0)  # warm-up
        repeat = args.repeat if i == 0 else 1
        wall, cpu, finite = best_batch(repeat, params, t, v_x, delta, x0)
        print(f"batch of {args.batch} vehicles (+-20 %), {name}: {wall:.2f} s "
              f"(best of {repeat}; CPU {cpu:.2f} s), finite: {finite}")


if __name__ == "__main__":
    main()
