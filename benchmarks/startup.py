"""Startup time of the lazyveh-ctrl command line against its peers, measured in the same run.

Each command is a fresh subprocess of ``sys.executable``, timed whole-process (wall clock,
``time.perf_counter`` around ``subprocess.run``); the table reports the median of ``--repeat``
runs (at least 5) with the commands interleaved round-robin, so load drifts on the shared
machine affect them all alike, after ``--warmup`` discarded rounds. Peers: ``python -c "import
numpy"`` and ``python -c "import control"``. The CLI runs as ``python -m lazyveh_ctrl ...``;
the ``lazyveh-ctrl`` console script adds only its own tiny startup (the entry-point wrapper).
The last rows are in-process times, printed by a child process: the first
``steady_state_gains(car, 20.0)`` after ``import lazyveh_ctrl`` and
``Vehicle.from_preset("chapter")`` (name resolved beforehand: the call alone), and the same
including the lazy lookup of the name, i.e. the import of ``lazyveh_ctrl.plant``.
The goals are reported as PASS/MISS; the script exits 0 either way.

    python benchmarks/startup.py [--repeat 7] [--warmup 1] [--format text|json]
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from importlib.metadata import PackageNotFoundError, version

FIRST_CALL = """\
import time
import lazyveh_ctrl
car = lazyveh_ctrl.Vehicle.from_preset("chapter")
t0 = time.perf_counter()
gains = lazyveh_ctrl.steady_state_gains
t1 = time.perf_counter()
gains(car, 20.0)
t2 = time.perf_counter()
print(t2 - t1, t2 - t0)
"""

CLI = [sys.executable, "-m", "lazyveh_ctrl"]

# (row label, argv, goal key); the goal keys are evaluated in goal() below.
COMMANDS = [
    ('python -c "import numpy"', [sys.executable, "-c", "import numpy"], None),
    ('python -c "import control"', [sys.executable, "-c", "import control"], None),
    ("lazyveh-ctrl steady-state --preset chapter --vx 20",
     CLI + ["steady-state", "--preset", "chapter", "--vx", "20"], "numpy x3"),
    ("lazyveh-ctrl --help", CLI + ["--help"], "numpy x3"),
    ("lazyveh-ctrl follow --road chapter-road-2 --vx 22 --law static",
     CLI + ["follow", "--road", "chapter-road-2", "--vx", "22", "--law", "static"],
     "control +1s"),
    ("lazyveh-ctrl presets", CLI + ["presets"], None),
    ("lazyveh-ctrl icr --x0 0.5 --y0 80", CLI + ["icr", "--x0", "0.5", "--y0", "80"], None),
    ("lazyveh-ctrl road check chapter-road-2 --vx 18",
     CLI + ["road", "check", "chapter-road-2", "--vx", "18"], None),
]
FIRST_CALL_ROWS = [("first steady_state_gains(car, 20.0) [in-process]", "50 ms"),
                   ("  same incl. lazy import of lazyveh_ctrl.plant [in-process]", None)]
NUMPY, CONTROL = COMMANDS[0][0], COMMANDS[1][0]


def goal(key, t_numpy, t_control):
    """(description, limit [s]) of a goal key, or (None, None)."""
    if key == "numpy x3":
        return "<= 3.0 x import numpy", 3.0 * t_numpy
    if key == "control +1s":
        return "<= import control + 1.0 s", t_control + 1.0
    if key == "50 ms":
        return "<= 0.050 s", 0.050
    return None, None


def run_once(argv):
    """Wall time of one subprocess and its stdout."""
    start = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, check=True, text=True)
    return time.perf_counter() - start, done.stdout


def measure(repeat, warmup):
    """Whole-process times per command and the in-process first-call times, round-robin."""
    wall = {label: [] for label, _, _ in COMMANDS}
    first = {label: [] for label, _ in FIRST_CALL_ROWS}
    for i in range(warmup + repeat):
        keep = i >= warmup
        for label, argv, _ in COMMANDS:
            elapsed, _ = run_once(argv)
            if keep:
                wall[label].append(elapsed)
        _, out = run_once([sys.executable, "-c", FIRST_CALL])
        if keep:
            for (label, _), value in zip(FIRST_CALL_ROWS, out.split(), strict=True):
                first[label].append(float(value))
    return wall, first


def package_version(name):
    try:
        return version(name)
    except PackageNotFoundError:
        return "not installed"


def build_report(args):
    load_before = os.getloadavg()
    wall, first = measure(args.repeat, args.warmup)
    load_after = os.getloadavg()
    t_numpy = statistics.median(wall[NUMPY])
    t_control = statistics.median(wall[CONTROL])
    rows = []
    entries = [(label, argv, wall[label], key) for label, argv, key in COMMANDS]
    entries += [(label, None, first[label], key) for label, key in FIRST_CALL_ROWS]
    for label, argv, times, key in entries:
        median = statistics.median(times)
        text, limit = goal(key, t_numpy, t_control)
        rows.append({
            "command": label,
            "argv": argv,
            "kind": "whole process" if argv else "in-process",
            "median_s": median,
            "times_s": times,
            "ratio_import_numpy": median / t_numpy,
            "ratio_import_control": median / t_control,
            "goal": text,
            "limit_s": limit,
            "status": None if limit is None else ("PASS" if median <= limit else "MISS"),
        })
    return {
        "python": platform.python_version(),
        "python_executable": sys.executable,
        "numpy": package_version("numpy"),
        "control": package_version("control"),
        "lazyveh_ctrl": package_version("lazyveh-ctrl"),
        "repeat": args.repeat,
        "warmup": args.warmup,
        "loadavg_before": list(load_before),
        "loadavg_after": list(load_after),
        "cpu_count": os.cpu_count(),
        "rows": rows,
    }


def print_text(report):
    print(f"python {report['python']} ({report['python_executable']}), numpy {report['numpy']}, "
          f"control {report['control']}, lazyveh-ctrl {report['lazyveh_ctrl']}")
    print(f"median of {report['repeat']} runs per row (round-robin, {report['warmup']} warm-up "
          f"round(s) discarded), {report['cpu_count']} CPUs")
    load = ", ".join(f"{x:.2f}" for x in report["loadavg_before"])
    print(f"load average before: {load}")
    width = max(len(row["command"]) for row in report["rows"])
    print(f"{'command':<{width}}  {'median [s]':>10}  {'/numpy':>7}  {'/control':>8}  goal")
    for row in report["rows"]:
        status = ""
        if row["goal"]:
            status = f"{row['goal']} ({row['limit_s']:.3f} s): {row['status']}"
        print(f"{row['command']:<{width}}  {row['median_s']:>10.4f}  "
              f"{row['ratio_import_numpy']:>7.2f}  {row['ratio_import_control']:>8.2f}  {status}")
    load = ", ".join(f"{x:.2f}" for x in report["loadavg_after"])
    print(f"load average after:  {load}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7,
                        help="runs per command, the median is reported (at least 5)")
    parser.add_argument("--warmup", type=int, default=1,
                        help="discarded round-robin rounds before the measured ones")
    parser.add_argument("--format", choices=("text", "json"), default="text")
    args = parser.parse_args()
    if args.repeat < 5:
        parser.error("--repeat must be at least 5")
    if args.warmup < 0:
        parser.error("--warmup must be >= 0")
    report = build_report(args)
    if args.format == "json":
        print(json.dumps(report, indent=2))
    else:
        print_text(report)


if __name__ == "__main__":
    main()
