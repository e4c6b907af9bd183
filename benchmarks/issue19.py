"""Issue 19's table in one run: every row, its measured value, its peer and the ratio.

Run: python benchmarks/issue19.py [--quick] [--rows KEY,KEY] [--kernel numpy|numba] [--json FILE]

The rows, in the issue's order (``ROWS``: key, owning module, owner). Each is
measured by ``issue19_<key>(quick=False) -> issue19_table.Row`` in the owning
benchmark module. To add or replace a row, define ``issue19_<key>`` in the module
named in ``ROWS``: nothing here changes. ``--quick`` runs each row on a smaller
case, which the row's case column names (a smoke run, not the goal). The load
average is printed before and after: ratios are measured within one run, on a
machine that may be shared. Every row runs with one BLAS thread per process unless
``OPENBLAS_NUM_THREADS`` says otherwise. ``--kernel numba`` runs the rows whose function
takes ``kernel=`` on the compiled kernel (the ``[fast]`` extra,
``lazyveh_ctrl.core.accel``); every row prints the kernel it ran (default numpy, the
library's default).
"""

import os

# One BLAS thread per process unless the environment sets it, before numpy loads (the
# Monte Carlo row's workers fill the cores; OpenBLAS's idle threads spin-wait on small
# products): every row and every peer run under the same setting, printed in the header.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib  # noqa: E402
import inspect  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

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

def _row(key, module, quick, kernel):
    fn = getattr(importlib.import_module(module), f"issue19_{key}", None)
    if fn is None:
        raise SystemExit(f"no measurement for row {key!r} (define issue19_{key} in {module}.py)")
    if "kernel" in inspect.signature(fn).parameters:
        return fn(quick=quick, kernel=kernel)
    return fn(quick=quick)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller cases (a smoke run)")
    ap.add_argument("--rows", default="", help="comma-separated keys (default all)")
    ap.add_argument("--json", default="", help="also write the rows to this JSON file")
    ap.add_argument("--kernel", choices=("numpy", "numba"), default="numpy",
                    help="the kernel of the rows that take one (numba: the [fast] extra)")
    args = ap.parse_args(argv)
    keys = [k for k in args.rows.split(",") if k] or [k for k, _, _ in ROWS]
    unknown = set(keys) - {k for k, _, _ in ROWS}
    if unknown:
        ap.error(f"unknown rows {sorted(unknown)}; known: {[k for k, _, _ in ROWS]}")
    load0 = os.getloadavg()[0]
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "unset")
    print(f"issue 19, every row in one run{' (quick: smaller cases)' if args.quick else ''}; "
          f"{os.cpu_count()} cores, load average {load0:.2f}, OPENBLAS_NUM_THREADS {threads}; "
          f"--kernel {args.kernel}")
    rows = []
    for i, (key, module, owner) in enumerate(ROWS, 1):
        if key not in keys:
            continue
        t0 = time.perf_counter()
        row = _row(key, module, args.quick, args.kernel)
        rows.append((i, owner, row, time.perf_counter() - t0))
        print(f"  row {i} ({key}) measured in {rows[-1][-1]:.0f} s", flush=True)
    width = max(len(r.path) for _, _, r, _ in rows)
    print(f"\n{'#':>2} {'path':{width}s} {'measured':>10s}  {'ratio':>7s}  {'goal':24s} met")
    for i, _, r, _ in rows:
        print(f"{i:2d} {r.path:{width}s} {r.value:>10s}  {r.ratio_text():>7s}  {r.goal:24s} "
              f"{'yes' if r.met else 'NO'}")
    print()
    for i, owner, r, _ in rows:
        print(f"{i:2d} {r.case}; peer: {r.peer}; kernel: {r.kernel}; owner {owner}")
        if r.bound:
            print(f"   bound: {r.bound}")
    met = sum(r.met for _, _, r, _ in rows)
    if args.json:
        import dataclasses
        import json

        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"load_before": load0, "load_after": os.getloadavg()[0],
                       "blas_threads": threads, "quick": args.quick,
                       "rows": [dict(dataclasses.asdict(r), row=i, owner=owner, seconds=sec)
                                for i, owner, r, sec in rows]}, f, indent=1)
    print(f"\n{met} of {len(rows)} rows meet their goal; load average {load0:.2f} before, "
          f"{os.getloadavg()[0]:.2f} after")
    return 0 if math.isfinite(met) else 1


if __name__ == "__main__":
    sys.exit(main())
