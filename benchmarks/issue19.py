"""Issue 19's table in one run: every row, its measured value, its peer and the ratio.

Run: python benchmarks/issue19.py [--quick] [--rows KEY,KEY] [--json FILE]

The rows, in the issue's order (``ROWS``: key, owning module, owner). Each is
measured by ``issue19_<key>(quick=False) -> issue19_table.Row`` in the owning
benchmark module; where that module does not define it (yet), by the provisional
``_fallback_<key>`` here, built from the existing benchmarks. To add or replace a
row, define ``issue19_<key>`` in the module named in ``ROWS``: nothing here
changes. ``--quick`` runs each row on a smaller case, which the row's case column
names (a smoke run, not the goal). The load average is printed before and after:
ratios are measured within one run, on a machine that may be shared. Every row runs
with one BLAS thread per process unless ``OPENBLAS_NUM_THREADS`` says otherwise.
"""

import os

# One BLAS thread per process unless the environment sets it, before numpy loads (the
# Monte Carlo row's workers fill the cores; OpenBLAS's idle threads spin-wait on small
# products): every row and every peer run under the same setting, printed in the header.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from issue19_table import at_most, best, faster  # noqa: E402

#: key, module, owner (in the order of the issue's table)
ROWS = [
    ("saturating", "simulate", "sat"),
    ("speed_ramp", "simulate", "lpv"),
    ("constant_speed", "simulate", "ovh"),
    ("open_loop", "monte_carlo", "geom"),
    ("fiala_sweep", "monte_carlo", "sat"),
    ("varying_batch", "speed_profile", "lpv"),
    ("monte_carlo", "monte_carlo", "ovh"),
]

SPREAD = {"cornering_stiffness_front": 0.2, "cornering_stiffness_rear": 0.2, "mass": 0.1,
          "yaw_inertia": 0.1}


def _fallback_saturating(quick=False):
    import dataclasses

    from lazyveh_ctrl import Tire, Vehicle, maneuvers, simulate
    from lazyveh_ctrl.nonlinear import simulate_nonlinear

    car = Vehicle.from_preset("chapter")
    m2 = maneuvers.chapter_steer_ramp(car)
    sat = dataclasses.replace(car, tire=Tire("fiala", mu=0.9))
    t_lin, _ = best(lambda: simulate(car, m2), 20 if quick else 100)
    t_sat, rk = best(lambda: simulate_nonlinear(sat, m2), 3 if quick else 10)
    ref = simulate_nonlinear(sat, m2, engine="scipy")  # DOP853 at rtol 1e-12
    pos = float(np.max(np.hypot(rk.states[2] - ref.states[2], rk.states[3] - ref.states[3])))
    row = at_most("simulate_nonlinear (Fiala, chapter steer ramp), default engine",
                  f"{m2.name}, {pos:.1e} m from DOP853 at 1e-12 (goal 1e-6)", t_sat,
                  "linear fast engine", t_lin, 5,
                  "4 RK4 stages a step, each a Python-level tire-law pair (provisional row)")
    row.met = row.met and pos <= 1e-6
    return row


def _fallback_speed_ramp(quick=False):
    import control as ct

    from lazyveh_ctrl import Vehicle, maneuvers, path_model, simulate

    car = Vehicle.from_preset("chapter")
    m = maneuvers.chapter_speed_ramp(car)
    resp = simulate(car, m)
    t, x0 = resp.time, m.initial_state(car)
    u = np.vstack(m.inputs(t))
    t_fast, _ = best(lambda: simulate(car, m), 50 if quick else 200)
    t_ct, _ = best(lambda: ct.input_output_response(path_model(car), t, u, x0), 1 if quick else 3)
    return faster("simulate, chapter speed ramp (varying v_x)", f"{t.size} samples", t_fast,
                  "ct.input_output_response", t_ct, 50,
                  "~400 distinct sixth-order Magnus step maps (provisional row)")


def _fallback_open_loop(quick=False):
    from lazyveh_ctrl import Vehicle, roads, sweep

    car, road = Vehicle.from_preset("chapter"), roads.chapter_road_2()
    n = 100 if quick else 1000
    kw = {"spread": SPREAD, "n": n, "seed": 2024, "road": road, "v_x": 22.0}
    sweep("follow", car, **dict(kw, n=2), law="inverse", feedback="lqr")
    sweep("follow", car, **dict(kw, n=2), law="static", backend="kernel")
    closed, _ = best(lambda: sweep("follow", car, **kw, law="inverse", feedback="lqr"), 1,
                     time.process_time)
    opened, _ = best(lambda: sweep("follow", car, **kw, law="static", backend="kernel"), 1,
                     time.process_time)
    return at_most("sweep('follow'), static law, no feedback (open loop, kernel)",
                   f"{n} cars, road 2, 22 m/s, CPU-s", opened,
                   "the same sweep with inverse + LQR", closed, 1.5,
                   "the exact projection of far-off-road samples (provisional row)",
                   unit_ms=False)


def _fallback_fiala_sweep(quick=False):
    import dataclasses

    from lazyveh_ctrl import Tire, Vehicle, roads, sweep

    car, road = Vehicle.from_preset("chapter"), roads.chapter_road_2()
    sat = dataclasses.replace(car, tire=Tire("fiala", mu=0.9))
    n = 50 if quick else 1000
    kw = {"spread": SPREAD, "n": n, "seed": 2024, "road": road, "v_x": 22.0,
          "law": "inverse", "feedback": "lqr"}
    sweep("follow", car, **dict(kw, n=2))
    linear, _ = best(lambda: sweep("follow", car, **kw), 1, time.process_time)
    fiala, _ = best(lambda: sweep("follow", sat, **kw), 1, time.process_time)
    return at_most("sweep('follow'), Fiala plant, inverse + LQR",
                   f"{n} cars, road 2, 22 m/s, CPU-s", fiala, "the linear car", linear, 3,
                   "the full-series path: the tire law on Python floats (provisional row)",
                   unit_ms=False)


def _fallback_varying_batch(quick=False):
    from lazyveh_ctrl import Vehicle, maneuvers
    from lazyveh_ctrl.core.integrate import simulate_path

    car = Vehicle.from_preset("chapter")
    m = maneuvers.chapter_speed_ramp(car)
    n = 500 if quick else 10_000
    rng = np.random.default_rng(20261213)
    params = car.params * (1 + 0.2 * rng.uniform(-1, 1, (n, 6)))
    t = m.timepts()
    v, d = m.inputs(t)
    x0 = np.zeros((n, 5))
    simulate_path(params[:2], t, v, d, x0[:2])
    t_var, _ = best(lambda: simulate_path(params, t, v, d, x0), 1)
    v_mean = np.full(t.size, float(np.mean(v)))
    t_const, _ = best(lambda: simulate_path(params, t, v_mean, d, x0), 1)
    return at_most("simulate batch, varying v_x (chapter speed ramp), all states",
                   f"{n:,} cars, {t.size} samples (kernel)", t_var,
                   "the constant-speed batch of the same size", t_const, 2,
                   "per-car sixth-order Magnus step maps (provisional row)", unit_ms=False)


def _row(key, module, quick):
    try:
        mod = importlib.import_module(module)
        fn = getattr(mod, f"issue19_{key}", None)
    except ImportError:
        fn = None
    provisional = fn is None
    if fn is None:
        fn = globals().get(f"_fallback_{key}")
    if fn is None:
        raise SystemExit(f"no measurement for row {key!r} (define issue19_{key} in {module}.py)")
    return fn(quick=quick), provisional


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller cases (a smoke run)")
    ap.add_argument("--rows", default="", help="comma-separated keys (default all)")
    ap.add_argument("--json", default="", help="also write the rows to this JSON file")
    args = ap.parse_args(argv)
    keys = [k for k in args.rows.split(",") if k] or [k for k, _, _ in ROWS]
    unknown = set(keys) - {k for k, _, _ in ROWS}
    if unknown:
        ap.error(f"unknown rows {sorted(unknown)}; known: {[k for k, _, _ in ROWS]}")
    load0 = os.getloadavg()[0]
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "unset")
    print(f"issue 19, every row in one run{' (quick: smaller cases)' if args.quick else ''}; "
          f"{os.cpu_count()} cores, load average {load0:.2f}, OPENBLAS_NUM_THREADS {threads}")
    rows = []
    for i, (key, module, owner) in enumerate(ROWS, 1):
        if key not in keys:
            continue
        t0 = time.perf_counter()
        row, provisional = _row(key, module, args.quick)
        rows.append((i, owner, provisional, row, time.perf_counter() - t0))
        print(f"  row {i} ({key}) measured in {rows[-1][-1]:.0f} s", flush=True)
    width = max(len(r.path) for _, _, _, r, _ in rows)
    print(f"\n{'#':>2} {'path':{width}s} {'measured':>10s}  {'ratio':>7s}  {'goal':24s} met")
    for i, _, _, r, _ in rows:
        print(f"{i:2d} {r.path:{width}s} {r.value:>10s}  {r.ratio_text():>7s}  {r.goal:24s} "
              f"{'yes' if r.met else 'NO'}")
    print()
    for i, owner, provisional, r, _ in rows:
        print(f"{i:2d} {r.case}; peer: {r.peer}; kernel: {r.kernel}; owner {owner}"
              + (" (provisional row of issue19.py)" if provisional else ""))
        if r.bound:
            print(f"   bound: {r.bound}")
    met = sum(r.met for _, _, _, r, _ in rows)
    if args.json:
        import dataclasses
        import json

        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"load_before": load0, "load_after": os.getloadavg()[0],
                       "blas_threads": threads, "quick": args.quick,
                       "rows": [dict(dataclasses.asdict(r), row=i, owner=owner,
                                     provisional=provisional, seconds=sec)
                                for i, owner, provisional, r, sec in rows]}, f, indent=1)
    print(f"\n{met} of {len(rows)} rows meet their goal; load average {load0:.2f} before, "
          f"{os.getloadavg()[0]:.2f} after")
    return 0 if math.isfinite(met) else 1


if __name__ == "__main__":
    sys.exit(main())
