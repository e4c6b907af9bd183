"""Command-line interface: ``lazyveh-ctrl`` (also ``python -m lazyveh_ctrl``).

Each sub-command parses its flags, converts degrees to radians at once,
calls the library and prints a table or JSON on stdout. Bad input prints a
single line on stderr and exits with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings

import numpy as np

from .core.conventions import ENGINES, FEEDBACKS, LAWS
from .errors import LazyVehError, LazyVehWarning

__all__ = ["main"]


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line on stderr, exit 2 (raised to main)
        raise _UsageError(f"{self.prog}: {message}")


def _vehicle_from_args(args):
    from .vehicle import Vehicle

    if getattr(args, "vehicle", None):
        return Vehicle.from_toml(args.vehicle)
    return Vehicle.from_preset(args.preset)


def _add_vehicle_flags(p):
    group = p.add_mutually_exclusive_group()
    group.add_argument("--preset", default="chapter",
                       help="vehicle preset name (default: chapter); see `lazyveh-ctrl presets`")
    group.add_argument("--vehicle", metavar="FILE.toml", help="vehicle TOML file")


def _json_number(x):
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        raise LazyVehError(f"internal: non-finite number {x!r} in JSON output")
    return x


def _print_json(obj):
    print(json.dumps(obj, indent=2, allow_nan=False))


# -- steady-state ------------------------------------------------------------
def _cmd_steady_state(args):
    from .plant import LateralPlantFamily, check_speed, handling, steady_state_gains

    car = _vehicle_from_args(args)
    h = handling(car)
    if args.vx is None:
        speeds = np.arange(5.0, 35.0, 5.0)
        if h.critical_speed is not None:
            speeds = speeds[speeds < 0.98 * h.critical_speed]
    else:
        speeds = np.atleast_1d(check_speed(args.vx, "--vx"))
    gains = steady_state_gains(car, speeds)
    poles = LateralPlantFamily(car, speeds).poles()
    names = ("S_y", "S_r", "S_beta", "S_a", "S_kappa")
    rows = []
    for v, g, p in zip(speeds, gains, poles, strict=True):
        row = {"v_x": float(v)}
        row.update({n: float(x) for n, x in zip(names, g, strict=True)})
        row["poles"] = [[float(z.real), float(z.imag)] for z in p]
        rows.append(row)
    summary = {
        "vehicle": car.to_dict(),
        "stability_factor": h.stability_factor,
        "steer_behaviour": h.steer_behaviour,
        "critical_speed": _json_number(h.critical_speed),
        "characteristic_speed": _json_number(h.characteristic_speed),
        "tangent_speed": _json_number(h.tangent_speed),
        "units": {"v_x": "m/s", "S_y": "m/s/rad", "S_r": "1/s", "S_beta": "1",
                  "S_a": "m/s^2/rad", "S_kappa": "1/(m rad)", "poles": "1/s",
                  "stability_factor": "s^2/m^2", "speeds": "m/s"},
        "rows": rows,
    }
    if args.format == "json":
        _print_json(summary)
        return
    print(f"vehicle {car.name or args.vehicle}: K = {h.stability_factor:.6g} s^2/m^2 "
          f"({h.steer_behaviour})")
    for label, value in (("characteristic speed", h.characteristic_speed),
                         ("critical speed", h.critical_speed),
                         ("tangent speed", h.tangent_speed)):
        print(f"  {label:21s} {'-' if value is None else f'{value:.4f} m/s'}")
    header = f"{'v_x [m/s]':>10} " + " ".join(f"{n:>11}" for n in names) + "   poles [1/s]"
    print(header)
    for row in rows:
        pole_text = ", ".join(f"{re_:.3f}{im:+.3f}j" for re_, im in row["poles"])
        print(f"{row['v_x']:10.3f} " + " ".join(f"{row[n]:11.5g}" for n in names)
              + f"   {pole_text}")


def _cmd_presets(args):
    from .vehicle import Vehicle

    if args.format == "json":
        _print_json({"vehicles": {n: Vehicle.from_preset(n).to_dict()
                                  for n in Vehicle.presets()}})
        return
    for name in Vehicle.presets():
        car = Vehicle.from_preset(name)
        print(f"{name:16s} m={car.mass:g} kg a1={car.a1:g} m a2={car.a2:g} m "
              f"Iz={car.yaw_inertia:g} kg m^2 C1={car.cornering_stiffness_front:g} N/rad "
              f"C2={car.cornering_stiffness_rear:g} N/rad")


# -- maneuver ------------------------------------------------------------------
def _cmd_maneuver(args):
    from . import maneuvers
    from .laziness import compare_qss
    from .simulation import simulate

    car = _vehicle_from_args(args)
    man = maneuvers.from_preset(args.name, car)
    resp = simulate(car, man, engine=args.engine)
    cmp = compare_qss(car, man, resp)
    x0 = man.initial_state(car)
    summary = {
        "maneuver": man.name,
        "description": man.description,
        "vehicle": car.to_dict(),
        "engine": args.engine,
        "inputs": {
            "time": man.time.tolist(),
            "v_x": man.v_x.tolist(),
            "delta": man.delta.tolist(),
            "initial_state": dict(zip(("v_y", "r", "X", "Y", "psi"), x0.tolist(),
                                      strict=True)),
            "units": {"time": "s", "v_x": "m/s", "delta": "rad", "v_y": "m/s",
                      "r": "rad/s", "X": "m", "Y": "m", "psi": "rad"},
        },
        "signals": cmp.summary(),
    }
    if args.plot:
        _plot_maneuver(cmp, args.plot)
    if args.format == "json":
        _print_json(summary)
        return
    print(f"{man.name}: {man.description}")
    print(f"  vehicle {car.name or args.vehicle}, engine {args.engine}")
    print("  delta at breakpoints [deg]: "
          + ", ".join(f"{math.degrees(d):.4f}" for d in man.delta))
    print("  v_x at breakpoints [m/s]:   " + ", ".join(f"{v:g}" for v in man.v_x))
    print(f"  initial state: v_y = {x0[0]:.5f} m/s, r = {x0[1]:.5f} rad/s")
    print(f"{'signal':>7} {'max|err|':>12} {'rel':>8} {'t_max [s]':>10} {'lag_ls [s]':>11} "
          f"{'lag_an [s]':>11}  unit")
    for name, rec in summary["signals"].items():
        def fmt(x, spec):
            return "-" if x is None else format(x, spec)

        print(f"{name:>7} {fmt(rec['max_abs_error'], '12.5g')} "
              f"{fmt(rec['max_rel_error'], '8.3%')} {fmt(rec['t_of_max'], '10.3f')} "
              f"{fmt(rec['lag_ls'], '11.4f')} {fmt(rec['lag_analytic'], '11.4f')}  "
              f"{rec['unit']}")


def _save_figure(draw, path):
    """Draw a figure with ``draw()`` under the Agg backend and write it to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = draw()
    try:
        fig.savefig(path, dpi=120)
    except OSError as exc:
        raise LazyVehError(f"--plot: cannot write {path!r}: {exc.strerror}") from None
    finally:
        plt.close(fig)


def _plot_maneuver(cmp, path):
    def draw():
        import matplotlib.pyplot as plt

        from .plotting.transient import plot_qss_comparison

        fig, axes = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
        for ax, name in zip(axes, ("v_y", "r", "a_y"), strict=True):
            plot_qss_comparison(cmp, name, ax=ax)
        fig.tight_layout()
        return fig

    _save_figure(draw, path)


# -- icr -------------------------------------------------------------------------
def _cmd_icr(args):
    from .maps import inverse_icr

    car = _vehicle_from_args(args)
    kw = {}
    if args.vx_range is not None:
        kw["v_x_range"] = tuple(args.vx_range)
    if args.ay_max is not None:
        kw["a_y_max"] = args.ay_max
    sol = inverse_icr(car, args.x0, args.y0, **kw)
    out = {"x_0": args.x0, "y_0": args.y0, "v_x": float(sol.v_x), "delta": float(sol.delta),
           "delta_deg": math.degrees(float(sol.delta)), "a_y": float(sol.a_y),
           "beta": float(sol.beta), "kappa": float(sol.kappa),
           "units": {"x_0": "m", "y_0": "m", "v_x": "m/s", "delta": "rad",
                     "delta_deg": "deg", "a_y": "m/s^2", "beta": "rad", "kappa": "1/m"}}
    if args.format == "json":
        _print_json(out)
        return
    print(f"ICR (x_0, y_0) = ({args.x0:g}, {args.y0:g}) m  <-  v_x = {out['v_x']:.6g} m/s, "
          f"delta = {out['delta_deg']:.6g} deg ({out['delta']:.6g} rad)")
    print(f"  a_y = {out['a_y']:.5g} m/s^2, beta = {out['beta']:.5g} rad, "
          f"kappa = {out['kappa']:.5g} 1/m")


def _register_transient(sub):
    from .maneuvers import presets

    p = sub.add_parser("maneuver", help="simulate a chapter maneuver and compare with QSS")
    p.add_argument("--name", required=True, choices=presets())
    _add_vehicle_flags(p)
    p.add_argument("--engine", choices=ENGINES, default="fast",
                   help="simulation engine (default: fast)")
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.add_argument("--plot", metavar="FILE.png", help="write QSS vs transient of v_y, r, a_y")
    p.set_defaults(func=_cmd_maneuver)

    p = sub.add_parser("icr", help="inverse ICR: the (v_x, delta) giving a body-frame ICR")
    p.add_argument("--x0", type=float, required=True, help="longitudinal ICR coordinate [m]")
    p.add_argument("--y0", type=float, required=True, help="lateral ICR coordinate [m]")
    _add_vehicle_flags(p)
    p.add_argument("--vx-range", type=float, nargs=2, metavar=("VMIN", "VMAX"),
                   help="allowed speeds [m/s] (default 1 60)")
    p.add_argument("--ay-max", type=float, help="lateral-acceleration limit [m/s^2]")
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.set_defaults(func=_cmd_icr)


# -- roads and path following ----------------------------------------------------
def _road_from_arg(value: str):
    from . import roads

    if value in roads.presets():
        return roads.Road.from_preset(value)
    if value.endswith(".toml"):
        return roads.Road.from_toml(value)
    raise LazyVehError(f"--road must be a preset ({', '.join(roads.presets())}) or a .toml "
                       f"file, got {value!r}")


def _cmd_follow(args):
    from .errors import InfeasibleRoadError
    from .follow import follow_road
    from .plant import check_speed
    from .vehicle import Vehicle

    car = _vehicle_from_args(args)
    plant = Vehicle.from_toml(args.plant_vehicle) if args.plant_vehicle else None
    road = _road_from_arg(args.road)
    v = float(check_speed(args.vx, "--vx"))
    feedback = None if args.feedback == "none" else args.feedback
    try:
        res = follow_road(car, road, v, law=args.law, feedback=feedback, plant=plant,
                          check=not args.no_check)
    except InfeasibleRoadError as exc:
        raise InfeasibleRoadError(str(exc).replace("pass check=False", "pass --no-check")) \
            from None
    out = res.to_dict()
    if args.plot:
        _plot_follow(res, args.plot)
    if args.format == "json":
        _print_json(out)
        return
    print(f"road {road.name or args.road} at v_x = {v:g} m/s, law {args.law}, feedback "
          f"{args.feedback}, plant {plant.name if plant else car.name}")
    rows = (("max cross-track error", out["max_cross_track_error"], "m"),
            ("rms cross-track error", out["rms_cross_track_error"], "m"),
            ("final heading error", out["final_heading_error"], "rad"),
            ("max steer", out["max_steer"], "rad"),
            ("max steer rate", out["max_steer_rate"], "rad/s"),
            ("max lateral acceleration", out["max_lateral_acceleration"], "m/s^2"))
    for label, value, unit in rows:
        print(f"  {label:25s} {'-' if value is None else format(value, '.6g')} {unit}")
    print(f"  feasible {out['feasible']}")
    for w in out["warnings"]:
        print(f"  warning: {w}")


def _plot_follow(res, path):
    def draw():
        from .plotting.roads import plot_road_following

        return plot_road_following(res).figure

    _save_figure(draw, path)


def _cmd_road_check(args):
    from .feasibility import check_feasibility
    from .plant import check_speed

    car = _vehicle_from_args(args)
    road = _road_from_arg(args.file)
    rep = check_feasibility(car, road, float(check_speed(args.vx, "--vx")))
    out = rep.to_dict()
    if args.format == "json":
        _print_json(out)
        return
    print(f"road {road.name or args.file} ({road.length:.2f} m) at v_x = {args.vx:g} m/s, "
          f"vehicle {car.name or args.vehicle}")
    for key, value in out.items():
        if key in ("road", "vehicle", "warnings"):
            continue
        print(f"  {key:28s} {value}")
    for w in out["warnings"]:
        print(f"  warning: {w}")
    if not out["feasible"]:
        print("  NOT FEASIBLE at this speed")


def _register_roads(sub):
    p = sub.add_parser("follow", help="follow a road with a steering law (and feedback)")
    p.add_argument("--road", required=True,
                   help="chapter-road-1, chapter-road-2, s-curve or a road TOML file")
    p.add_argument("--vx", type=float, required=True, help="constant speed [m/s]")
    p.add_argument("--law", choices=LAWS, default="static",
                   help="feed-forward steering law (default: static)")
    p.add_argument("--feedback", choices=[f or "none" for f in FEEDBACKS], default="none",
                   help="feedback on the path errors (default: none)")
    _add_vehicle_flags(p)
    p.add_argument("--plant-vehicle", metavar="FILE.toml",
                   help="simulate this car instead of the controller's model")
    p.add_argument("--no-check", action="store_true",
                   help="simulate even if the road is infeasible at this speed")
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.add_argument("--plot", metavar="FILE.png", help="write the road, path and ICR figure")
    p.set_defaults(func=_cmd_follow)

    p = sub.add_parser("road", help="road tools")
    road_sub = p.add_subparsers(dest="road_command", required=True, parser_class=_Parser)
    q = road_sub.add_parser("check", help="feasibility of a road at a constant speed")
    q.add_argument("file", help="road TOML file or preset name")
    q.add_argument("--vx", type=float, required=True, help="constant speed [m/s]")
    _add_vehicle_flags(q)
    q.add_argument("--format", choices=("table", "json"), default="table")
    q.set_defaults(func=_cmd_road_check)


# -- reproduce -------------------------------------------------------------------
def _cmd_reproduce(args):
    from .report import reproduce

    car = _vehicle_from_args(args)
    result = reproduce(car, out=args.out, quick=args.quick)
    if args.format == "json":
        _print_json(result.summary())
        return
    print(f"wrote {len(result.figures)} figures, numbers.json, report.md and index.html to "
          f"{result.out} in {result.wall_time:.1f} s")
    for fig in result.figures:
        if fig.skipped:
            print(f"  skipped {fig.file}: {fig.skipped}")
    verdicts = [r.verdict for r in result.rows]
    print("  " + ", ".join(f"{v}: {verdicts.count(v)}" for v in dict.fromkeys(verdicts)))
    print(f"{'quantity':58s} {'chapter':>16s} {'computed':>20s} {'rel. diff':>10s}  verdict")
    for row in result.rows:
        quantity, chapter, computed, rel, _ = row.cells()
        print(f"{quantity[:58]:58s} {chapter:>16s} {computed:>20s} {rel:>10s}  {row.verdict}")


def _cmd_reproduction_docs(args):
    from pathlib import Path

    from .report import reproduction_table, write_docs

    if not Path(args.docs).is_dir():
        raise LazyVehError(f"reproduction-docs: the docs folder {args.docs!r} does not exist")
    for path in write_docs(reproduction_table(), args.docs):
        print(path)


def _register_report(sub):
    p = sub.add_parser("reproduce", help="run every study of the chapter and write a report "
                                         "(figures, numbers.json, report.md, index.html)")
    _add_vehicle_flags(p)
    p.add_argument("--out", default="lazyveh-report", metavar="DIR",
                   help="output folder (default: ./lazyveh-report/)")
    p.add_argument("--quick", action="store_true",
                   help="coarse run: coarser grids, fewer Monte Carlo samples")
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("reproduction-docs",
                       help="write the docs' reproduction notes for the chapter's vehicle: "
                            "DOCS/reproduction.md and DOCS/_generated/reproduction_table.rst")
    p.add_argument("docs", metavar="DOCS", help="the docs folder (docs/ of the repository)")
    p.set_defaults(func=_cmd_reproduction_docs)


_COMMANDS = {"transient": _register_transient, "roads": _register_roads,
             "report": _register_report}


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="lazyveh-ctrl",
                     description="Vehicle lateral dynamics: the lazy-vehicle chapter as a toolbox")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("steady-state", help="steady-state responses, handling and poles")
    _add_vehicle_flags(p)
    p.add_argument("--vx", type=float, nargs="+", metavar="V", help="speeds [m/s]")
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.set_defaults(func=_cmd_steady_state)

    p = sub.add_parser("presets", help="list the vehicle presets")
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.set_defaults(func=_cmd_presets)

    for register in _COMMANDS.values():
        register(sub)
    return parser


def main(argv=None) -> int:
    """Run the CLI; return the exit status (0 ok, 2 bad input, 1 failure)."""
    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
        with warnings.catch_warnings():
            warnings.simplefilter("always", LazyVehWarning)
            warnings.showwarning = _show_warning
            args.func(args)
    except _UsageError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except LazyVehError as exc:
        print(f"lazyveh-ctrl: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    return 0


def _show_warning(message, category, filename, lineno, file=None, line=None):
    print(f"lazyveh-ctrl: warning: {message}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
