"""Command-line interface: ``lazyveh-ctrl`` (also ``python -m lazyveh_ctrl``).

Each sub-command parses its flags, converts degrees to radians at once,
calls the library and prints a table or JSON on stdout. Bad input prints a
single line on stderr and exits with status 2, without a traceback; Ctrl-C
prints one line and exits with 130. Warnings are printed once the command has
succeeded, one line each, repeated ones summarised.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import sys
import warnings
from pathlib import Path

import numpy as np

from .core.conventions import ENGINES, FEEDBACKS, LAWS
from .errors import LazyVehError, LazyVehWarning, RoadDefinitionError, VehicleParameterError

__all__ = ["main"]

#: The exit statuses, as ``--help`` lists them.
EXIT_STATUS = """\
exit status:
  0    success
  1    internal failure (a bug: the traceback is printed; please report it)
  2    bad input or unusable output: one line on stderr, nothing written
  130  interrupted (Ctrl-C): one line on stderr; reproduce keeps the previous report"""

# A negative number literal, as float() reads it (underscores too, so that the
# number check refuses them by name): argparse then takes "--vx -inf" or
# "--vx -1e3" as a value, not as an unknown flag.
_NEGATIVE_NUMBER = re.compile(
    r"-(?:(?:[\d_]+\.?[\d_]*|\.[\d_]+)(?:e[-+]?[\d_]+)?|inf(?:inity)?|nan)\Z", re.IGNORECASE)
_LONGEST_LINE = 2000  # characters of one stderr line; the rest is counted, not printed


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("epilog", EXIT_STATUS)
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)
        # argparse's own pattern takes only "-1" and "-1.5" as numbers; there is no
        # public hook for it, and it has had this name since Python 3.2.
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):  # one line on stderr, exit 2 (raised to main)
        raise _UsageError(f"{self.prog}: {message}")


# -- argument types ----------------------------------------------------------------
def _number(text: str) -> float:
    """The type of every number flag: what :class:`float` reads, except underscores.

    Range checks are the library's (speeds, limits); here only the syntax is.
    """
    if "_" in text:
        raise argparse.ArgumentTypeError(
            f"expected a plain number (digits, '.', 'e'; no underscores), got {text!r}")
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number (e.g. 20 or 1.5e3), got {text!r}") from None


def _nonempty(text: str) -> str:
    """The type of file and name flags: an empty value is refused, never defaulted."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"must not be empty; give a file or name, got {text!r}")
    return text


def _plot_file(text: str) -> str:
    """The type of ``--plot``: a file in an existing folder, of a format matplotlib writes."""
    from matplotlib.backend_bases import FigureCanvasBase

    _nonempty(text)
    formats = FigureCanvasBase.get_supported_filetypes()
    path = Path(text)
    suffix = path.suffix[1:].lower()
    allowed = ", ".join(f".{f}" for f in sorted(formats))
    if suffix not in formats:
        got = f"'.{path.suffix[1:]}'" if suffix else "no suffix"
        raise argparse.ArgumentTypeError(
            f"the file name {text!r} must end in an image format ({allowed}); got {got}")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder; give a file name")
    if not path.parent.is_dir():
        raise argparse.ArgumentTypeError(
            f"the folder of {text!r} ({str(path.parent)!r}) does not exist")
    return text


# -- printing ----------------------------------------------------------------------
def _show(text) -> str:
    """A name as printed in a table: as is, or escaped (repr) if it has control characters."""
    text = str(text)
    return text if text.isprintable() else repr(text)


def _one_line(text: str) -> str:
    """One printable line: control characters (newlines too) escaped, very long text cut."""
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))
    if len(text) > _LONGEST_LINE:
        text = f"{text[:_LONGEST_LINE]} ... ({len(text) - _LONGEST_LINE:,} more characters)"
    return text


_NEGATIVE_ZERO = re.compile(r"\s*-[0.]+(?:e[-+]?\d+)?\s*")


def _fmt(x, spec: str) -> str:
    """``format(x, spec)`` without a negative zero (``-0``, ``-0.000`` print as ``0``)."""
    text = format(float(x) + 0.0, spec)
    if _NEGATIVE_ZERO.fullmatch(text):
        sign = "+" if "+" in spec else " " if text.startswith(" ") else ""
        text = text.replace("-", sign, 1)
    return text


def _speed(v) -> str:
    """A speed in m/s with at most 6 significant digits."""
    return f"{_fmt(v, '.6g')} m/s"


_NUMBER = re.compile(r"[-+]?(?:\d[\d,]*(?:\.\d*)?|\.\d+)(?:e[-+]?\d+)?|\binf\b|\bnan\b",
                     re.IGNORECASE)
_JUMP = re.compile(r"curvature jumps by (\S+) 1/m at the join at s = (\S+) m")


def _summarise(messages) -> list[str]:
    """Messages once each, one line each; repeats that differ only in numbers summarised.

    ``["curvature jumps by 0.002 1/m at the join at s = 1 m: ...", ...]``
    (9,999 of them) becomes ``["9,999 joins with curvature jumps; first at
    s = 1 m (by 0.002 1/m): ..."]``; other repeats keep their first message
    and count the rest.
    """
    groups: dict[str, list[str]] = {}
    for message in messages:
        line = _one_line(message)
        groups.setdefault(_NUMBER.sub("#", line), []).append(line)
    out = []
    for lines in groups.values():
        first, n = lines[0], len(dict.fromkeys(lines))
        jump = _JUMP.search(first)
        if n == 1:
            out.append(first)
        elif jump:
            rest = first[jump.end():]
            out.append(f"{n:,} joins with curvature jumps; first at s = {jump[2]} m "
                       f"(by {jump[1]} 1/m){rest}")
        else:
            out.append(f"{first} (and {n - 1:,} more like it)")
    return out


class _Warnings:
    """The warnings of one command, kept to be printed (summarised) if it succeeds.

    numpy's floating-point ``RuntimeWarning`` is not shown: the inputs that
    would cause one are refused before (one that comes through is a missing
    input check, and a test's ``np.errstate`` finds it).
    """

    def __init__(self):
        self.messages: list[str] = []

    def showwarning(self, message, category, filename, lineno, file=None, line=None):
        if not issubclass(category, RuntimeWarning):
            self.messages.append(str(message))

    def print(self) -> None:
        for line in _summarise(self.messages):
            print(f"lazyveh-ctrl: warning: {line}", file=sys.stderr)


def _in_flags(exc: LazyVehError, flags: dict[str, str]) -> LazyVehError:
    """``exc`` with the library's argument names replaced by the CLI's flags.

    ``{"v_x": "--vx"}`` turns "v_x must be below ..." into "--vx must be below ...".
    """
    text = str(exc)
    for name, flag in flags.items():
        text = re.sub(rf"(?<![\w-]){re.escape(name)} must\b", f"{flag} must", text)
    return type(exc)(text)


def _json_number(x):
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        raise LazyVehError(f"internal: non-finite number {x!r} in JSON output")
    return x + 0.0


def _print_json(obj):
    print(json.dumps(obj, indent=2, allow_nan=False))


# -- files ---------------------------------------------------------------------------
def _load(kind: str, flag: str, path: str, loader):
    """``loader(path)``, with a file that is not UTF-8 refused in one line."""
    try:
        return loader(path)
    except UnicodeDecodeError as exc:
        error = VehicleParameterError if kind == "vehicle" else RoadDefinitionError
        raise error(f"{flag}: {kind} file {path!r} is not UTF-8 text (byte {exc.start}); "
                    "TOML files are UTF-8") from None


def _vehicle_file(flag: str, path: str):
    from .vehicle import Vehicle

    return _load("vehicle", flag, path, Vehicle.from_toml)


def _vehicle_from_args(args):
    from .vehicle import Vehicle

    if getattr(args, "vehicle", None) is not None:
        return _vehicle_file("--vehicle", args.vehicle)
    return Vehicle.from_preset(args.preset)


def _vehicle_label(car, args) -> str:
    return _show(car.name or args.vehicle)


def _add_vehicle_flags(p):
    group = p.add_mutually_exclusive_group()
    group.add_argument("--preset", default="chapter", type=_nonempty,
                       help="vehicle preset name (default: chapter); see `lazyveh-ctrl presets`")
    group.add_argument("--vehicle", metavar="FILE.toml", type=_nonempty,
                       help="vehicle TOML file")


def _add_format_flag(p):
    p.add_argument("--format", choices=("table", "json"), default="table")


# -- steady-state ------------------------------------------------------------------
def _cmd_steady_state(args):
    from .errors import CriticalSpeedError
    from .plant import LateralPlantFamily, check_speed, handling, steady_state_gains

    car = _vehicle_from_args(args)
    h = handling(car)
    if args.vx is None:
        speeds = np.arange(5.0, 35.0, 5.0)
        if h.critical_speed is not None:
            speeds = speeds[speeds < 0.98 * h.critical_speed]
    else:
        speeds = np.atleast_1d(check_speed(args.vx, "--vx"))
    try:
        gains = steady_state_gains(car, speeds)
    except CriticalSpeedError as exc:
        raise _in_flags(exc, {"v_x": "--vx"}) from None
    poles = LateralPlantFamily(car, speeds).poles()
    names = ("S_y", "S_r", "S_beta", "S_a", "S_kappa")
    rows = []
    for v, g, p in zip(speeds, gains, poles, strict=True):
        row = {"v_x": float(v)}
        row.update({n: float(x) + 0.0 for n, x in zip(names, g, strict=True)})
        row["poles"] = [[float(z.real) + 0.0, float(z.imag) + 0.0] for z in p]
        rows.append(row)
    summary = {
        "vehicle": car.to_dict(),
        "stability_factor": float(h.stability_factor) + 0.0,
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
    print(f"vehicle {_vehicle_label(car, args)}: K = {_fmt(h.stability_factor, '.6g')} "
          f"s^2/m^2 ({h.steer_behaviour})")
    for label, value in (("characteristic speed", h.characteristic_speed),
                         ("critical speed", h.critical_speed),
                         ("tangent speed", h.tangent_speed)):
        print(f"  {label:21s} {'-' if value is None else _speed(value)}")
    header = f"{'v_x [m/s]':>10} " + " ".join(f"{n:>11}" for n in names) + "   poles [1/s]"
    print(header)
    for row in rows:
        pole_text = ", ".join(f"{_fmt(re_, '.3f')}{_fmt(im, '+.3f')}j"
                              for re_, im in row["poles"])
        print(f"{_fmt(row['v_x'], '10.6g')} " + " ".join(_fmt(row[n], "11.5g") for n in names)
              + f"   {pole_text}")


def _cmd_presets(args):
    from .vehicle import Vehicle

    if args.format == "json":
        _print_json({"vehicles": {n: Vehicle.from_preset(n).to_dict()
                                  for n in Vehicle.presets()}})
        return
    for name in Vehicle.presets():
        car = Vehicle.from_preset(name)
        print(f"{_show(name):16s} m={car.mass:g} kg a1={car.a1:g} m a2={car.a2:g} m "
              f"Iz={car.yaw_inertia:g} kg m^2 C1={car.cornering_stiffness_front:g} N/rad "
              f"C2={car.cornering_stiffness_rear:g} N/rad")


# -- maneuver ------------------------------------------------------------------------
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
    print(f"  vehicle {_vehicle_label(car, args)}, engine {args.engine}")
    print("  delta at breakpoints [deg]: "
          + ", ".join(_fmt(math.degrees(d), ".4f") for d in man.delta))
    print("  v_x at breakpoints [m/s]:   " + ", ".join(_fmt(v, "g") for v in man.v_x))
    print(f"  initial state: v_y = {_fmt(x0[0], '.5f')} m/s, r = {_fmt(x0[1], '.5f')} rad/s")
    print(f"{'signal':>7} {'max|err|':>12} {'rel':>8} {'t_max [s]':>10} {'lag_ls [s]':>11} "
          f"{'lag_an [s]':>11}  unit")

    def fmt(x, spec):
        return "-" if x is None else _fmt(x, spec)

    for name, rec in summary["signals"].items():
        print(f"{name:>7} {fmt(rec['max_abs_error'], '12.5g')} "
              f"{fmt(rec['max_rel_error'], '8.3%')} {fmt(rec['t_of_max'], '10.3f')} "
              f"{fmt(rec['lag_ls'], '11.4f')} {fmt(rec['lag_analytic'], '11.4f')}  "
              f"{rec['unit']}")


def _save_figure(draw, path):
    """Draw a figure with ``draw()`` under the Agg backend and write it to ``path``.

    The file is written beside ``path`` under a temporary name and renamed
    into place when complete, so an interrupted run leaves no half-written
    figure (and replaces a symlink rather than writing through it).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = draw()
    target = Path(path)
    part = target.with_name(f".{target.name}.{os.getpid()}.part")
    try:
        with open(part, "xb") as fh:
            fig.savefig(fh, format=target.suffix[1:].lower(), dpi=120)
        os.replace(part, target)
    except OSError as exc:
        raise LazyVehError(f"--plot: cannot write {path!r}: {exc.strerror or exc}") from None
    finally:
        plt.close(fig)
        if part.exists():
            part.unlink()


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


# -- icr -----------------------------------------------------------------------------
def _cmd_icr(args):
    from .maps import inverse_icr

    car = _vehicle_from_args(args)
    kw = {}
    if args.vx_range is not None:
        kw["v_x_range"] = tuple(args.vx_range)
    if args.ay_max is not None:
        kw["a_y_max"] = args.ay_max
    try:
        sol = inverse_icr(car, args.x0, args.y0, **kw)
    except LazyVehError as exc:
        raise _in_flags(exc, {"v_x_range": "--vx-range", "a_y_max": "--ay-max"}) from None
    out = {"x_0": args.x0, "y_0": args.y0, "v_x": float(sol.v_x), "delta": float(sol.delta),
           "delta_deg": math.degrees(float(sol.delta)), "a_y": float(sol.a_y),
           "beta": float(sol.beta), "kappa": float(sol.kappa),
           "units": {"x_0": "m", "y_0": "m", "v_x": "m/s", "delta": "rad",
                     "delta_deg": "deg", "a_y": "m/s^2", "beta": "rad", "kappa": "1/m"}}
    if args.format == "json":
        _print_json(out)
        return
    print(f"ICR (x_0, y_0) = ({_fmt(args.x0, 'g')}, {_fmt(args.y0, 'g')}) m  <-  "
          f"v_x = {_speed(out['v_x'])}, delta = {_fmt(out['delta_deg'], '.6g')} deg "
          f"({_fmt(out['delta'], '.6g')} rad)")
    print(f"  a_y = {_fmt(out['a_y'], '.5g')} m/s^2, beta = {_fmt(out['beta'], '.5g')} rad, "
          f"kappa = {_fmt(out['kappa'], '.5g')} 1/m")


def _register_transient(sub):
    from .maneuvers import presets

    p = sub.add_parser("maneuver", help="simulate a chapter maneuver and compare with QSS")
    p.add_argument("--name", required=True, choices=presets())
    _add_vehicle_flags(p)
    p.add_argument("--engine", choices=ENGINES, default="fast",
                   help="simulation engine (default: fast)")
    _add_format_flag(p)
    p.add_argument("--plot", metavar="FILE.png", type=_plot_file,
                   help="write QSS vs transient of v_y, r, a_y (png, pdf, svg ...)")
    p.set_defaults(func=_cmd_maneuver)

    p = sub.add_parser("icr", help="inverse ICR: the (v_x, delta) giving a body-frame ICR")
    p.add_argument("--x0", type=_number, required=True, help="longitudinal ICR coordinate [m]")
    p.add_argument("--y0", type=_number, required=True, help="lateral ICR coordinate [m]")
    _add_vehicle_flags(p)
    p.add_argument("--vx-range", type=_number, nargs=2, metavar=("VMIN", "VMAX"),
                   help="allowed speeds [m/s] (default 1 60)")
    p.add_argument("--ay-max", type=_number, help="lateral-acceleration limit [m/s^2]")
    _add_format_flag(p)
    p.set_defaults(func=_cmd_icr)


# -- roads and path following --------------------------------------------------------
def _road_from_arg(flag: str, value: str):
    from . import roads

    if value in roads.presets():
        return roads.Road.from_preset(value)
    if value.lower().endswith(".toml"):
        return _load("road", flag, value, roads.Road.from_toml)
    raise RoadDefinitionError(f"{flag} must be a preset ({', '.join(roads.presets())}) or a "
                              f".toml file, got {value!r}")


def _infeasible(car, road, v, exc):
    """``follow``'s refusal of an infeasible road in one line, its reasons summarised.

    The library's message lists every reason (a road of 10,000 joins gives
    9,999); the CLI summarises them and names its own flag.
    """
    from .errors import InfeasibleRoadError
    from .feasibility import check_feasibility

    rep = check_feasibility(car, road, v)
    if rep.feasible or not rep.warnings:  # refused for another reason: keep its words
        return InfeasibleRoadError(str(exc).replace("pass check=False", "pass --no-check"))
    return InfeasibleRoadError(
        f"road {road.name!r} is infeasible at v_x = {_speed(v)} for vehicle "
        f"{car.name or '(unnamed)'}: {'; '.join(_summarise(rep.warnings))} "
        "(pass --no-check to simulate anyway)")


def _cmd_follow(args):
    from .errors import InfeasibleRoadError
    from .follow import follow_road
    from .plant import check_speed

    car = _vehicle_from_args(args)
    plant = (_vehicle_file("--plant-vehicle", args.plant_vehicle)
             if args.plant_vehicle is not None else None)
    road = _road_from_arg("--road", args.road)
    v = float(check_speed(args.vx, "--vx"))
    feedback = None if args.feedback == "none" else args.feedback
    try:
        res = follow_road(car, road, v, law=args.law, feedback=feedback, plant=plant,
                          check=not args.no_check)
    except InfeasibleRoadError as exc:
        raise _infeasible(car, road, v, exc) from None
    out = res.to_dict()
    if args.plot:
        _plot_follow(res, args.plot)
    if args.format == "json":
        _print_json(out)
        return
    print(f"road {_show(road.name or args.road)} at v_x = {_speed(v)}, law {args.law}, "
          f"feedback {args.feedback}, plant {_show(plant.name if plant else car.name)}")
    rows = (("max cross-track error", out["max_cross_track_error"], "m"),
            ("rms cross-track error", out["rms_cross_track_error"], "m"),
            ("final heading error", out["final_heading_error"], "rad"),
            ("max steer", out["max_steer"], "rad"),
            ("max steer rate", out["max_steer_rate"], "rad/s"),
            ("max lateral acceleration", out["max_lateral_acceleration"], "m/s^2"))
    for label, value, unit in rows:
        print(f"  {label:25s} {'-' if value is None else _fmt(value, '.6g')} {unit}")
    print(f"  feasible {out['feasible']}")
    for w in _summarise(out["warnings"]):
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
    road = _road_from_arg("FILE", args.file)
    v = float(check_speed(args.vx, "--vx"))
    rep = check_feasibility(car, road, v)
    out = rep.to_dict()
    if args.format == "json":
        _print_json(out)
        return
    print(f"road {_show(road.name or args.file)} ({_fmt(road.length, '.2f')} m) at "
          f"v_x = {_speed(v)}, vehicle {_vehicle_label(car, args)}")
    for key, value in out.items():
        if key in ("road", "vehicle", "warnings"):
            continue
        shown = _fmt(value, ".6g") if isinstance(value, float) else _show(value)
        print(f"  {key:28s} {shown}")
    for w in _summarise(out["warnings"]):
        print(f"  warning: {w}")
    if not out["feasible"]:
        print("  NOT FEASIBLE at this speed")


def _register_roads(sub):
    p = sub.add_parser("follow", help="follow a road with a steering law (and feedback)")
    p.add_argument("--road", required=True, type=_nonempty,
                   help="chapter-road-1, chapter-road-2, s-curve or a road TOML file")
    p.add_argument("--vx", type=_number, required=True, help="constant speed [m/s]")
    p.add_argument("--law", choices=LAWS, default="static",
                   help="feed-forward steering law (default: static)")
    p.add_argument("--feedback", choices=[f or "none" for f in FEEDBACKS], default="none",
                   help="feedback on the path errors (default: none)")
    _add_vehicle_flags(p)
    p.add_argument("--plant-vehicle", metavar="FILE.toml", type=_nonempty,
                   help="simulate this car instead of the controller's model")
    p.add_argument("--no-check", action="store_true",
                   help="simulate even if the road is infeasible at this speed")
    _add_format_flag(p)
    p.add_argument("--plot", metavar="FILE.png", type=_plot_file,
                   help="write the road, path and ICR figure (png, pdf, svg ...)")
    p.set_defaults(func=_cmd_follow)

    p = sub.add_parser("road", help="road tools")
    road_sub = p.add_subparsers(dest="road_command", required=True, parser_class=_Parser)
    q = road_sub.add_parser("check", help="feasibility of a road at a constant speed")
    q.add_argument("file", metavar="FILE", type=_nonempty,
                   help="road TOML file or preset name")
    q.add_argument("--vx", type=_number, required=True, help="constant speed [m/s]")
    _add_vehicle_flags(q)
    _add_format_flag(q)
    q.set_defaults(func=_cmd_road_check)


# -- reproduce -----------------------------------------------------------------------
def _cmd_reproduce(args):
    from .report import reproduce

    car = _vehicle_from_args(args)
    result = reproduce(car, out=args.out, quick=args.quick)
    if args.format == "json":
        _print_json(result.summary())
        return
    print(f"wrote {len(result.figures)} figures, numbers.json, report.md and index.html to "
          f"{_show(result.out)} in {result.wall_time:.1f} s")
    for fig in result.figures:
        if fig.skipped:
            print(f"  skipped {fig.file}: {_one_line(fig.skipped)}")
    verdicts = [r.verdict for r in result.rows]
    print("  " + ", ".join(f"{v}: {verdicts.count(v)}" for v in dict.fromkeys(verdicts)))
    print(f"{'quantity':58s} {'chapter':>16s} {'computed':>20s} {'rel. diff':>10s}  verdict")
    for row in result.rows:
        quantity, chapter, computed, rel, _ = row.cells()
        print(f"{quantity[:58]:58s} {chapter:>16s} {computed:>20s} {rel:>10s}  {row.verdict}")


def _cmd_reproduction_docs(args):
    from .report import reproduction_table, write_docs

    if not Path(args.docs).is_dir():
        raise LazyVehError(f"reproduction-docs: the docs folder {args.docs!r} does not exist")
    try:
        written = write_docs(reproduction_table(), args.docs)
    except OSError as exc:
        raise LazyVehError(f"reproduction-docs: cannot write into {args.docs!r}: "
                           f"{exc.strerror or exc}") from None
    for path in written:
        print(path)


def _register_report(sub):
    p = sub.add_parser("reproduce", help="run every study of the chapter and write a report "
                                         "(figures, numbers.json, report.md, index.html)")
    _add_vehicle_flags(p)
    p.add_argument("--out", default="lazyveh-report", metavar="DIR", type=_nonempty,
                   help="output folder (default: ./lazyveh-report/); the report's files "
                        "are replaced only when the new report is complete")
    p.add_argument("--quick", action="store_true",
                   help="coarse run: coarser grids, fewer Monte Carlo samples")
    _add_format_flag(p)
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("reproduction-docs",
                       help="write the docs' reproduction notes for the chapter's vehicle: "
                            "DOCS/reproduction.md and DOCS/_generated/reproduction_table.rst")
    p.add_argument("docs", metavar="DOCS", type=_nonempty,
                   help="the docs folder (docs/ of the repository)")
    p.set_defaults(func=_cmd_reproduction_docs)


_COMMANDS = {"transient": _register_transient, "roads": _register_roads,
             "report": _register_report}


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="lazyveh-ctrl",
                     description="Vehicle lateral dynamics: the lazy-vehicle chapter as a toolbox")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("steady-state", help="steady-state responses, handling and poles")
    _add_vehicle_flags(p)
    p.add_argument("--vx", type=_number, nargs="+", metavar="V", help="speeds [m/s]")
    _add_format_flag(p)
    p.set_defaults(func=_cmd_steady_state)

    p = sub.add_parser("presets", help="list the vehicle presets")
    _add_format_flag(p)
    p.set_defaults(func=_cmd_presets)

    for register in _COMMANDS.values():
        register(sub)
    return parser


def _interrupted(command: str | None, exc: KeyboardInterrupt) -> str:
    if exc.args:  # reproduce had swapped the new report in already
        return f"lazyveh-ctrl: interrupted; {_one_line(exc.args[0])}"
    if command == "reproduce":
        return "lazyveh-ctrl: interrupted; previous report kept"
    return "lazyveh-ctrl: interrupted"


def main(argv=None) -> int:
    """Run the CLI and return its exit status.

    Parameters
    ----------
    argv : list of str, optional
        The arguments; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 on success, 2 on bad input (one line on stderr), 130 when
        interrupted (Ctrl-C; one line on stderr). An internal failure (a
        bug) raises, which Python reports with a traceback and status 1.
    """
    log, command = _Warnings(), None
    try:
        parser = _build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help
            return exc.code if isinstance(exc.code, int) else 0
        command = args.command
        with warnings.catch_warnings():
            warnings.simplefilter("always", LazyVehWarning)
            warnings.showwarning = log.showwarning
            args.func(args)
        log.print()
    except _UsageError as exc:
        print(_one_line(exc), file=sys.stderr)
        return 2
    except LazyVehError as exc:
        print(f"lazyveh-ctrl: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print(_interrupted(command, exc), file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (``| head``): stop quietly, and keep Python's own
        # flush at exit from reporting the broken pipe once more.
        with contextlib.suppress(OSError, ValueError):  # no real stdout (a test's capture)
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
