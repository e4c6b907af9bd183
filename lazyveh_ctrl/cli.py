"""Command-line interface: ``lazyveh-ctrl`` (also ``python -m lazyveh_ctrl``).

Each sub-command parses its flags, converts degrees to radians at once,
calls the library and prints a table or JSON on stdout. Bad input prints a
single line on stderr and exits with status 2, without a traceback; a
completed check that says "not feasible" exits with 3; Ctrl-C prints one line
and exits with 130. Warnings are printed once the command has succeeded, one
line each, repeated ones summarised.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import stat
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np

from . import __version__
from .core.conventions import (
    CRITICAL_FRACTION,
    DELTA_MAX,
    DELTA_RATE_MAX,
    DT,
    ENGINES,
    FEEDBACKS,
    FMVSS126_A_FROM,
    ICR_V_X_RANGE,
    ISO3888_2_PATHS,
    LAWS,
    LIMIT_RANGES,
    LONGITUDINAL_LIMITS,
    PARAMETER_UNITS,
    PROVING_GROUND_TESTS,
    SIGNAL_UNITS,
    STEADY_STATE_NAMES,
    STEADY_STATE_UNITS,
    finite_or_none,
    no_negative_zero,
)
from .core.model import LINEAR_TIRE_A_Y
from .errors import (
    LazyVehError,
    LazyVehWarning,
    ManeuverError,
    OptionError,
    RoadDefinitionError,
    SpeedProfileError,
    VehicleParameterError,
    check_positive,
    plain_numbers,
)

__all__ = ["EXIT_DIVERGED", "EXIT_NOT_FEASIBLE", "main"]

#: Exit status of a completed check that says "not feasible".
EXIT_NOT_FEASIBLE = 3

#: The exit statuses, as ``--help`` lists them.
EXIT_STATUS = """\
exit status:
  0    success
  1    internal failure (a bug: the traceback is printed; please report it)
  2    bad input or unusable output: one line on stderr, no file written (also a full
       disk or a closed pipe on stdout)
  3    not feasible: a completed check says so (road check; follow unless --no-check;
       steady-state at or above the critical speed); or diverged: a run of an unstable
       car (maneuver, follow) grew past the divergence bound, printed as its result
  130  interrupted (Ctrl-C): one line on stderr; reproduce keeps the previous report"""

#: The one unit convention of every command, as ``--help`` states it.
UNITS_HELP = """\
units:
  tables print steer angles in deg (their rates in deg/s) and everything else in
  SI units (m, s, rad, kg, N), each with its unit in its header or beside it;
  gains per steer angle are per rad, as in the chapter. JSON and CSV are SI
  throughout (JSON with a 'units' key). Flags are SI except --steer-max [deg]
  and --steer-rate-max [deg/s]."""

#: The flag of each library argument that a flag gives as is (same name, same unit):
#: an error about the argument names the flag (:meth:`LazyVehError.named`).
FLAGS = {"v_x": "--vx", "v_x_range": "--vx-range", "a_y_max": "--ay-max",
         "a_x_min": "--ax-min", "a_x_max": "--ax-max", "v_x_max": "--vmax", "engine": "--engine",
         "dt": "--dt", "T_d": "--delay", "tau_s": "--lag", "pade_order": "--pade-order",
         "a_y": "--ay", "radius": "--radius", "steering_ratio": "--steering-ratio"}

#: The library's default limits, as the help texts print them (in the flags' units).
AY_MAX_DEFAULT = LINEAR_TIRE_A_Y  # [m/s^2], 0.5 g
STEER_MAX_DEFAULT_DEG = math.degrees(DELTA_MAX)  # [deg]
STEER_RATE_MAX_DEFAULT_DEG = math.degrees(DELTA_RATE_MAX)  # [deg/s]

# A negative number literal, as float() reads it (underscores too, so that the
# number check refuses them by name): argparse then takes "--vx -inf" or
# "--vx -1e3" as a value, not as an unknown flag.
_NEGATIVE_NUMBER = re.compile(
    r"-(?:(?:[\d_]+\.?[\d_]*|\.[\d_]+)(?:e[-+]?[\d_]+)?|inf(?:inity)?|nan)\Z", re.IGNORECASE)
_LONGEST_LINE = 2000  # characters of one stderr line; the rest is counted, not printed

FORMAT_HELP = ("output format: 'table' (rounded, units in the labels) or 'json' (SI units, "
               "full precision) (default: table)")
#: The footnote under the ``maneuver`` table (also in its ``--help``).
LAG_NOTES = (
    "err = transient - QSS; rel = max|err| / max|QSS|; t_max = time of max|err| [s]",
    "lag_ls: least-squares time shift tau that best fits transient(t) ~ QSS(t - tau) [s]",
    "lag_an: the lag the adiabatic correction predicts during the ramps, -offset / (dQSS/dt) "
    "[s]",
    "lags > 0: the transient lags the quasi-steady state (QSS); '-': the QSS signal "
    "hardly changes (no lag)")


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("epilog", f"{UNITS_HELP}\n\n{EXIT_STATUS}")
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        if kwargs.get("description"):  # raw (the epilog's table is), so wrapped here
            kwargs["description"] = "\n\n".join(
                textwrap.fill(par, 79) for par in kwargs["description"].split("\n\n"))
        super().__init__(*args, **kwargs)
        # argparse's own pattern takes only "-1" and "-1.5" as numbers; there is no
        # public hook for it, and it has had this name since Python 3.2.
        self._negative_number_matcher = _NEGATIVE_NUMBER
        # a command given without its sub-command prints this parser's help
        self.set_defaults(func=None, help_parser=self)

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


def _limit(name: str, unit: str, degrees: bool = False):
    """The type of a limit flag: a number (:func:`_number`), finite and in ``LIMIT_RANGES``.

    ``name`` is the library argument; ``degrees`` reads the flag in deg (deg/s).
    """
    low, high = (math.degrees(x) if degrees else x for x in LIMIT_RANGES[name])
    words = (f"> 0 {unit} and at most {high:g} {unit}" if low == 0 else
             f"< 0 {unit} and at least {low:g} {unit}")

    def limit(text: str) -> float:
        x = _number(text)
        inside = low < x <= high if low == 0 else low <= x < high
        if not (math.isfinite(x) and inside):
            raise argparse.ArgumentTypeError(f"must be finite and {words}, got {text!r}")
        return x

    return limit


def _nonempty(text: str) -> str:
    """The type of file and name flags: an empty value is refused, never defaulted."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"must not be empty; give a file or name, got {text!r}")
    return text


def _writable_file(text: str) -> Path:
    """A file name to write: not empty, not a folder, in a folder that exists.

    What is there already must be a regular file (replaced) or a stream that
    takes writes (:func:`_output_kind`).
    """
    _nonempty(text)
    path = Path(text)
    try:
        kind = _output_kind(path)
        parent_is_dir = path.parent.is_dir()
    except OSError as exc:  # a name over 255 bytes, a path through a file, a loop
        raise argparse.ArgumentTypeError(
            f"cannot write {text!r}: {exc.strerror or exc}") from None
    if kind == "folder":
        raise argparse.ArgumentTypeError(f"{text!r} is a folder; give a file name")
    if kind not in ("file", "stream"):
        raise argparse.ArgumentTypeError(
            f"cannot write {text!r}: it is a {kind}, not a file, a character device "
            "(/dev/null, a terminal) or a FIFO")
    if not parent_is_dir:
        raise argparse.ArgumentTypeError(
            f"the folder of {text!r} ({str(path.parent)!r}) does not exist")
    return path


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
    if suffix == "pgf":  # matplotlib's PGF writer runs TeX to measure the text
        import shutil

        import matplotlib

        tex = matplotlib.rcParams["pgf.texsystem"]
        if shutil.which(tex) is None:
            raise argparse.ArgumentTypeError(
                f"{text!r}: a .pgf figure needs {tex} (matplotlib's pgf.texsystem), which is "
                "not on PATH; install it or write .pdf or .svg")
    _writable_file(text)
    return text


#: The ``--csv`` value that means standard output.
STDOUT = "-"


def _csv_file(text: str) -> str:
    """The type of ``--csv``: a file in an existing folder, or ``-`` for stdout."""
    if text != STDOUT:
        _writable_file(text)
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


def _unit(unit: str) -> str:
    """A unit as a table header prints it: ``1`` (a ratio) as ``-``."""
    return "-" if unit == "1" else unit


def _degrees(x):
    """An angle [rad] (or a rate [rad/s]) in deg (deg/s) for a table; None stays None."""
    return None if x is None else math.degrees(x)


def _speed(v) -> str:
    """A speed in m/s with at most 6 significant digits."""
    return f"{_fmt(v, '.6g')} m/s"


class _Warnings:
    """The warnings of one command, kept to be printed (summarised) if it succeeds.

    Warnings from one line of code (category, file, line: Python's own notion
    of "the same warning") print as one line, the first message with a count
    of the others.

    numpy's floating-point ``RuntimeWarning`` is not shown: the inputs that
    would cause one are refused before (one that comes through is a missing
    input check, and a test's ``np.errstate`` finds it).
    """

    def __init__(self):
        self.messages: dict[tuple, dict[str, None]] = {}

    def showwarning(self, message, category, filename, lineno, file=None, line=None):
        if not issubclass(category, RuntimeWarning):
            where = (category, filename, lineno)
            self.messages.setdefault(where, {})[_one_line(message)] = None

    def print(self) -> None:
        """One line per line of code that warned: its first message, and how many more."""
        for lines in self.messages.values():
            first, *more = lines
            rest = f" (and {len(more):,} more like it)" if more else ""
            print(f"lazyveh-ctrl: warning: {first}{rest}", file=sys.stderr)


def _json_number(x):
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        raise LazyVehError(f"internal: non-finite number {x!r} in JSON output")
    return x + 0.0


def _print_json(obj):
    """Every command's JSON: SI numbers, no NaN, and no negative zero (-0.0 is 0.0)."""
    print(json.dumps(no_negative_zero(obj), indent=2, allow_nan=False))


# -- files ---------------------------------------------------------------------------
def _load(kind: str, flag: str, path: str, loader):
    """``loader(path)``, with a file that is not UTF-8 refused in one line."""
    try:
        return loader(path)
    except UnicodeDecodeError as exc:
        error = {"vehicle": VehicleParameterError, "maneuver": ManeuverError,
                 "speed profile": SpeedProfileError}.get(kind, RoadDefinitionError)
        raise error(f"{flag}: {kind} file {path!r} is not UTF-8 text (byte {exc.start}); "
                    "TOML files are UTF-8") from None


#: Longest file-name stem of a part file [bytes]: the part name (stem, pid and
#: suffix) stays within the 255 bytes a file name may have.
_PART_STEM_BYTES = 200


def _output_kind(path) -> str:
    """What an output file name is now, which decides how it is written.

    ``"file"``: a regular file, or nothing yet (a dangling symlink too):
    written to a part file and renamed into place (:func:`_write_output`);
    a symlink to one is replaced, not followed. ``"stream"``: a character
    device (``/dev/null``, a terminal) or a FIFO, also through a symlink
    (``/dev/stdout``): written into as it is, never replaced.
    Otherwise what it is (``"folder"``, ``"block device"``, ``"socket"``):
    not written.

    Raises
    ------
    OSError
        If the name cannot be looked up (too long, through a file, a loop).
    """
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "file"
    if stat.S_ISREG(mode):
        return "file"
    if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
        return "stream"
    if stat.S_ISDIR(mode):
        return "folder"
    return "block device" if stat.S_ISBLK(mode) else "socket" if stat.S_ISSOCK(mode) else \
        "special file"


def _write_output(flag: str, path, write) -> None:
    """``write(binary file)`` into ``path``: a regular file atomically, a stream as it is.

    A regular file (or a new one) is written to a part file beside it and
    moved into place when complete: an interrupted run leaves no
    half-written file, and a symlink at ``path`` is replaced rather than
    written through. A character device or a FIFO (:func:`_output_kind`) is
    opened and written directly: renaming over it would replace the device
    (``/dev/null``) or leave the FIFO's reader with nothing.
    """
    target = Path(path)
    stem = target.name
    while len(os.fsencode(stem)) > _PART_STEM_BYTES:
        stem = stem[:-1]
    part = target.with_name(f".{stem}.{os.getpid()}.part")
    try:
        try:
            kind = _output_kind(target)
            if kind == "stream":
                with os.fdopen(os.open(target, os.O_WRONLY), "wb") as fh:
                    write(fh)
                return
            if kind != "file":
                raise LazyVehError(f"{flag}: cannot write {str(path)!r}: it is a {kind}")
            with open(part, "xb") as fh:
                write(fh)
            os.replace(part, target)
        except OSError as exc:
            raise LazyVehError(f"{flag}: cannot write {str(path)!r}: "
                               f"{exc.strerror or exc}") from None
    finally:
        if part.exists():
            part.unlink()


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


def _vehicle_source(args) -> str:
    """Where the controller's vehicle came from: ``--preset NAME`` or ``--vehicle FILE``."""
    if getattr(args, "vehicle", None) is not None:
        return f"--vehicle {_show(args.vehicle)}"
    return f"--preset {_show(args.preset)}"


def _add_vehicle_flags(p, role: str = "vehicle"):
    group = p.add_mutually_exclusive_group()
    group.add_argument("--preset", default="chapter", type=_nonempty,
                       help=f"{role}: a preset name (default: chapter); see "
                            "`lazyveh-ctrl presets`")
    group.add_argument("--vehicle", metavar="FILE.toml", type=_nonempty,
                       help=f"{role}: a vehicle TOML file (SI units; default: the preset)")


def _add_dt_flag(p, what: str):
    """``--dt``: the library's ``dt`` (maneuvers.time_grid's, FollowOptions'), same default."""
    p.add_argument("--dt", type=_number, metavar="S",
                   help=f"time step of {what} [s] (default: {DT:g})")


def _add_format_flag(p, series: bool = False):
    p.add_argument("--format", choices=("table", "json"), default="table", help=FORMAT_HELP)
    if series:
        p.add_argument("--series", action="store_true",
                       help="with --format json: include the time series (lists, SI units; "
                            "null where not finite, e.g. the ICR on straights) "
                            "(default: off)")


CSV_HELP = ("; '-' writes it on stdout instead of the table (not with --format json) "
            "(default: none)")


def _add_csv_flag(p, what: str | None = None):
    what = what or ("the time series: one column per named signal, SI units in the header "
                    "(e.g. 'time [s],v_y [m/s],...'; the time to 15 digits, so that the grid "
                    "reads as asked: 0.0, 0.01, ...); 'inf' where a signal is infinite (the "
                    "ICR on straights)")
    p.add_argument("--csv", metavar="FILE.csv|-", type=_csv_file,
                   help=f"write {what}{CSV_HELP}")


def _check_output_flags(args) -> None:
    """Refuse two outputs on stdout: ``--csv -`` takes the table's place, not the JSON's."""
    if getattr(args, "csv", None) == STDOUT and getattr(args, "format", None) == "json":
        raise _UsageError(f"lazyveh-ctrl {args.command}: argument --csv: '-' (stdout) "
                          "replaces the table; with --format json give a file name")


def _check_series_flags(args) -> None:
    if args.series and args.format != "json":
        raise _UsageError(f"lazyveh-ctrl {args.command}: argument --series: needs "
                          "--format json (use --csv FILE for a table of the series)")


# -- time series -----------------------------------------------------------------------
def _columns(time, signals, units) -> dict[str, tuple[np.ndarray, str]]:
    """``{name: (values, unit)}`` with time first; a name without a known unit gets '?'."""
    cols = {"time": (np.asarray(time, dtype=float), "s")}
    for name, values in signals:
        cols[name] = (np.asarray(values, dtype=float), units.get(name.removesuffix("_qss"), "?"))
    return cols


#: Significant digits of the ``time`` column of a CSV: the grid as asked for,
#: ``k dt`` without the noise of its last binary digit (0.35 rather than
#: 0.35000000000000003); 15 digits survive a round trip through a float.
TIME_DIGITS = 15


def _csv_text(columns: dict[str, tuple[np.ndarray, str]]) -> str:
    """The columns as CSV: a header ``name [unit]`` per column, one row per sample.

    Every number is written in full precision (``repr``), except the
    ``time`` column, rounded to :data:`TIME_DIGITS` significant digits.
    """
    header = ",".join(f"{name} [{unit}]" for name, (_, unit) in columns.items())
    cols = [[float(f"{t:.{TIME_DIGITS}g}") for t in values] if name == "time" else values
            for name, (values, _) in columns.items()]
    data = (np.vstack(cols).T + 0.0).tolist()
    return header + "\n" + "".join(",".join(map(repr, row)) + "\n" for row in data)


def _write_csv(path: str, columns: dict[str, tuple[np.ndarray, str]]) -> None:
    """Write :func:`_csv_text` of the columns to ``path``, or to stdout if it is ``-``."""
    text = _csv_text(columns)
    if path == STDOUT:
        sys.stdout.write(text)
        return
    _write_output("--csv", path, lambda fh: fh.write(text.encode()))


def _series_json(columns) -> dict:
    """The series for JSON: lists (None where not finite) and their units."""
    return {"series": {name: finite_or_none(values) for name, (values, _) in columns.items()},
            "series_units": {name: unit for name, (_, unit) in columns.items()}}


# -- steady-state ------------------------------------------------------------------
def _cmd_steady_state(args):
    from .errors import CriticalSpeedError
    from .plant import LateralPlantFamily, check_speed, handling, steady_state_gains

    car = _vehicle_from_args(args)
    h = handling(car)
    if args.vx is None:
        speeds = np.arange(5.0, 35.0, 5.0)
        speeds = speeds[speeds < CRITICAL_FRACTION * h.critical_speed]
    else:
        speeds = np.atleast_1d(check_speed(args.vx, "--vx"))
    # the poles exist at every speed; the gains only below the critical speed
    family = LateralPlantFamily(car, speeds)
    poles = family.poles()
    names = STEADY_STATE_NAMES
    rows, reasons = [], []
    for v, p, stable in zip(speeds, poles, family.stable(), strict=True):
        row = {"v_x": float(v), "steady_state": True, "stable": bool(stable)}
        try:
            g = steady_state_gains(car, float(v))
        except CriticalSpeedError as exc:
            reasons.append(str(exc.named(FLAGS)))
            row["steady_state"] = False
            row.update(dict.fromkeys(names))
        else:
            row.update({n: float(x) + 0.0 for n, x in zip(names, g, strict=True)})
        row["poles"] = [[float(z.real) + 0.0, float(z.imag) + 0.0] for z in p]
        rows.append(row)
    status = EXIT_NOT_FEASIBLE if reasons else 0
    summary = {
        "vehicle": car.to_dict(),
        "stability_factor": float(h.stability_factor) + 0.0,
        "steer_behaviour": h.steer_behaviour,
        "critical_speed": finite_or_none(h.critical_speed),  # inf (none) is null
        "characteristic_speed": _json_number(h.characteristic_speed),
        "tangent_speed": _json_number(h.tangent_speed),
        "units": {"v_x": "m/s", **STEADY_STATE_UNITS, "poles": "1/s",
                  "stability_factor": "s^2/m^2", "critical_speed": "m/s",
                  "characteristic_speed": "m/s", "tangent_speed": "m/s"},
        "rows": rows,
        "warnings": list(dict.fromkeys(reasons)),
    }
    if args.csv:
        _write_csv(args.csv, _steady_state_columns(rows, poles))
        if args.csv == STDOUT:
            return status
    if args.format == "json":
        _print_json(summary)
        return status
    print(f"vehicle {_vehicle_label(car, args)}: K = {_fmt(h.stability_factor, '.6g')} "
          f"s^2/m^2 ({h.steer_behaviour})")
    for label, value in (("characteristic speed", h.characteristic_speed),
                         ("critical speed", finite_or_none(h.critical_speed)),
                         ("tangent speed", h.tangent_speed)):
        print(f"  {label:21s} {'-' if value is None else _speed(value)}")
    labels = [f"{n} [{_unit(STEADY_STATE_UNITS[n])}]" for n in names]
    widths = [max(11, len(label)) for label in labels]
    print(f"{'v_x [m/s]':>10} "
          + " ".join(f"{label:>{w}}" for label, w in zip(labels, widths, strict=True))
          + "   poles [1/s]")
    gains_width = sum(widths) + len(widths) - 1
    for row in rows:
        pole_text = ", ".join(f"{_fmt(re_, '.3f')}{_fmt(im, '+.3f')}j"
                              for re_, im in row["poles"])
        if row["steady_state"]:
            gains = " ".join(_fmt(row[n], f"{w}.5g") for n, w in zip(names, widths,
                                                                      strict=True))
        else:
            unstable = "" if row["stable"] else " (unstable)"
            text = f"no steady state: at or above the critical speed{unstable}"
            gains = f"{text:^{gains_width}}"
        print(f"{_fmt(row['v_x'], '10.6g')} {gains}   {pole_text}")
    if reasons:
        print(f"  no steady state at {sum(not r['steady_state'] for r in rows)} of "
              f"{len(rows)} speeds: a pole >= 0 (or at 0 at the critical speed) means the "
              "response grows instead of settling")
    return status


def _steady_state_columns(rows, poles) -> dict[str, tuple[np.ndarray, str]]:
    """The ``steady-state`` rows as CSV columns, in SI units.

    v_x, the gains (nan without a steady state) and each pole's real and
    imaginary parts.
    """
    cols = {"v_x": (np.array([row["v_x"] for row in rows]), "m/s")}
    for name in STEADY_STATE_NAMES:
        cols[name] = (np.array([math.nan if row[name] is None else row[name]
                                for row in rows]), STEADY_STATE_UNITS[name])
    p = np.asarray(poles)
    for k in range(p.shape[1]):
        cols[f"pole_{k + 1}_real"] = (p[:, k].real, "1/s")
        cols[f"pole_{k + 1}_imag"] = (p[:, k].imag, "1/s")
    return cols


def _cmd_presets(args):
    from .vehicle import Vehicle

    if args.format == "json":
        _print_json({"vehicles": {n: Vehicle.from_preset(n).to_dict()
                                  for n in Vehicle.presets()},
                     "units": PARAMETER_UNITS})
        return
    for name in Vehicle.presets():
        car = Vehicle.from_preset(name)
        print(f"{_show(name):16s} m={car.mass:g} kg a1={car.a1:g} m a2={car.a2:g} m "
              f"Iz={car.yaw_inertia:g} kg m^2 C1={car.cornering_stiffness_front:g} N/rad "
              f"C2={car.cornering_stiffness_rear:g} N/rad")


# -- maneuver ------------------------------------------------------------------------
def _maneuver_file(flag: str, path: str, car):
    """``Maneuver.from_toml(path)``, checked for ``car``; its errors naming the flag."""
    from .maneuvers import Maneuver

    try:
        man = Maneuver.from_toml(path)
        man.check(car)
    except LazyVehError as exc:  # a bad speed is the plant's OperatingPointError
        raise type(exc)(f"{flag}: {exc}") from None
    return man


def _no_qss_note(car, man) -> str:
    """Why the QSS columns are '-' where the maneuver reaches the critical speed ('' if not)."""
    from .plant import below_critical, critical_speeds

    v_c = float(critical_speeds(car.params))
    if np.all(below_critical(man.v_x, v_c)):
        return ""
    return (f"no quasi-steady state at or above the critical speed {_fmt(v_c, '.6g')} m/s of "
            "the car (no steady state there): the QSS, its errors and lags are '-' there")


def _cmd_maneuver(args):
    from . import maneuvers
    from .laziness import compare_qss
    from .simulation import default_engine, simulate

    _check_series_flags(args)
    car = _vehicle_from_args(args)
    plant = _car_with_tire(args, car)
    if args.file is not None:
        man = _maneuver_file("--file", args.file, car)
    else:
        man = maneuvers.from_preset(args.name, car)
    try:
        timepts = None if args.dt is None else maneuvers.time_grid([man], dt=args.dt)
        resp = simulate(plant, man, engine=args.engine, timepts=timepts)
    except LazyVehError as exc:  # (not v_x: the maneuver's, not --vx)
        raise exc.named({k: FLAGS[k] for k in ("dt", "engine")}) from None
    engine = args.engine or default_engine(plant, man)
    # the chapter's prediction: QSS by the linear S-gains of the car
    cmp = compare_qss(car, man, resp)
    x0 = man.initial_state(car)
    cols = _columns(resp.time, [*((n, resp.inputs[n]) for n in resp.input_labels),
                                *((n, resp.outputs[n]) for n in resp.output_labels),
                                *((f"{n}_qss", cmp.qss.outputs[n])
                                  for n in cmp.qss.output_labels)], SIGNAL_UNITS)
    summary = {
        "maneuver": man.name,
        "description": man.description,
        "vehicle": car.to_dict(),
        "tire": plant.tire.model, "mu": plant.tire.mu,
        "engine": engine,
        "inputs": {
            "time": man.time.tolist(),
            "v_x": man.v_x.tolist(),
            "delta": man.delta.tolist(),
            "initial_state": dict(zip(("v_y", "r", "X", "Y", "psi"), x0.tolist(),
                                      strict=True)),
            "units": {"time": "s", "v_x": "m/s", "delta": "rad", "v_y": "m/s",
                      "r": "rad/s", "X": "m", "Y": "m", "psi": "rad"},
        },
        "signals": cmp.summary,
        "units": {"max_abs_error": "the signal's unit", "max_rel_error": "1",
                  "t_of_max": "s", "lag_ls": "s", "lag_analytic": "s"},
        "notes": {"lag_ls": LAG_NOTES[1].removeprefix("lag_ls: "),
                  "lag_analytic": LAG_NOTES[2].removeprefix("lag_an: ") + "; "
                                  + LAG_NOTES[3]},
    }
    no_qss = _no_qss_note(car, man)
    if no_qss:
        summary["notes"]["qss"] = no_qss
    if args.series:
        summary.update(_series_json(cols))
    if args.csv:
        _write_csv(args.csv, cols)
    if args.plot:
        _plot_maneuver(cmp, args.plot)
    if args.csv == STDOUT:
        return
    if args.format == "json":
        _print_json(summary)
        return
    print(f"{_show(man.name)}: {_show(man.description)}")
    tire = ("" if plant.tire.model == "linear" else
            f", simulated with the {plant.tire.model} tire (mu {plant.tire.mu:g}); QSS by the "
            "linear S-gains")
    print(f"  vehicle {_vehicle_label(car, args)}, engine {engine}{tire}")
    print("  delta at breakpoints [deg]: "
          + ", ".join(_fmt(math.degrees(d), ".4f") for d in man.delta))
    print("  v_x at breakpoints [m/s]:   " + ", ".join(_fmt(v, "g") for v in man.v_x))
    print(f"  initial state: v_y = {_fmt(x0[0], '.5f')} m/s, r = {_fmt(x0[1], '.5f')} rad/s")
    if no_qss:
        print(f"  {no_qss}")
    print(f"{'signal':>7} {'max|err|':>12} {'rel':>8} {'t_max [s]':>10} {'lag_ls [s]':>11} "
          f"{'lag_an [s]':>11}  unit")

    def fmt(x, width, spec):
        return "-".rjust(width) if x is None else _fmt(x, f"{width}{spec}")

    for name, rec in summary["signals"].items():
        print(f"{name:>7} {fmt(rec['max_abs_error'], 12, '.5g')} "
              f"{fmt(rec['max_rel_error'], 8, '.3%')} {fmt(rec['t_of_max'], 10, '.3f')} "
              f"{fmt(rec['lag_ls'], 11, '.4f')} {fmt(rec['lag_analytic'], 11, '.4f')}  "
              f"{rec['unit']}")
    for note in LAG_NOTES:
        print(f"  {note}")


def _save_figure(draw, path):
    """Draw a figure with ``draw()`` under the Agg backend and write it to ``path``.

    A regular file is written beside ``path`` under a temporary name and
    renamed into place when complete; a device or a FIFO is written as it is
    (:func:`_write_output`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = draw()
    try:
        _write_output("--plot", path, lambda fh: fig.savefig(
            fh, format=Path(path).suffix[1:].lower(), dpi=120))
    finally:
        plt.close(fig)


def _plot_maneuver(cmp, path):
    def draw():
        from .plotting.transient import plot_qss_comparison

        return plot_qss_comparison(cmp, ("v_y", "r", "a_y")).figure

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
    except LazyVehError as exc:  # icr has no steer flag: its limit is the library's
        raise exc.named(dict(FLAGS, delta_max="the steer limit")) from None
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


MANEUVER_FILE_HELP = """\
maneuver file (TOML, SI units), for --file:
  [maneuver]
  name = "my-ramp"                  # optional (default: the file name)
  time = [0.0, 1.0, 4.0]            # breakpoint times [s], strictly increasing
  v_x = [20.0, 20.0, 25.0]          # forward speed [m/s], > 0
  delta = [0.0, 0.02, 0.02]         # steer angle [rad]
  x0 = [0.0, 0.0, 0.0, 0.0, 0.0]    # optional initial state v_y [m/s], r [rad/s], X [m],
                                    # Y [m], psi [rad] (default: the steady state at t[0])
  both inputs are linear between the breakpoints."""


def _register_transient(sub):
    from .maneuvers import presets

    p = sub.add_parser(
        "maneuver", help="simulate a maneuver and compare it with the quasi-steady state (QSS)",
        description="Simulate a chapter maneuver (--name) or your own (--file) and compare "
                    "the transient with the quasi-steady state (QSS), signal by signal."
                    "\n\ntable columns:\n\n" + "\n\n".join(LAG_NOTES),
        epilog=f"{MANEUVER_FILE_HELP}\n\n{UNITS_HELP}\n\n{EXIT_STATUS}")
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--name", choices=presets(),
                       help="a chapter maneuver, built for the vehicle (no default)")
    which.add_argument("--file", metavar="M.toml", type=_nonempty,
                       help="your own maneuver: breakpoints of time [s], v_x [m/s] and "
                            "delta [rad] (format below; no default)")
    _add_vehicle_flags(p)
    p.add_argument("--engine", choices=ENGINES, default=None,
                   help="simulation engine: 'fast' (exact discretisation in numpy, the "
                        "linear tire only), 'control' (python-control "
                        "input_output_response) or 'scipy' (solve_ivp) (default: fast; with a "
                        "saturating --tire the package's DOP853, dop853, or scipy where stiff)")
    _add_tire_flags(p, "the simulated car; the QSS prediction stays the linear S-gains")
    _add_dt_flag(p, "the simulation's time grid (every breakpoint is on it too)")
    _add_format_flag(p, series=True)
    _add_csv_flag(p)
    p.add_argument("--plot", metavar="FILE.png", type=_plot_file,
                   help="write QSS vs transient of v_y, r, a_y (png, pdf, svg ...) "
                        "(default: none)")
    p.set_defaults(func=_cmd_maneuver)

    p = sub.add_parser("icr", help="inverse ICR: the (v_x, delta) giving a body-frame ICR")
    p.add_argument("--x0", type=_number, required=True,
                   help="longitudinal ICR coordinate x_0 [m], forward of the mass centre "
                        "(no default)")
    p.add_argument("--y0", type=_number, required=True,
                   help="lateral ICR coordinate y_0 [m], > 0 a left turn (no default)")
    _add_vehicle_flags(p)
    p.add_argument("--vx-range", type=_number, nargs=2, metavar=("VMIN", "VMAX"),
                   help="allowed speeds [m/s] (default: "
                        f"{' '.join(f'{v:g}' for v in ICR_V_X_RANGE)})")
    p.add_argument("--ay-max", type=_limit("a_y_max", "m/s^2"),
                   help=f"lateral-acceleration limit [m/s^2] (default: 0.5 g = "
                        f"{AY_MAX_DEFAULT:g})")
    _add_format_flag(p)
    p.set_defaults(func=_cmd_icr)


# -- roads and path following --------------------------------------------------------
def _road_from_arg(flag: str, value: str, args=None):
    """The road ``value`` names: a preset, a TOML file or an OpenDRIVE file.

    An ``.xodr`` file is read with ``--road-id``, ``--lane``, ``--s-range`` and
    ``--allow-gaps`` of ``args``; the import (:func:`lazyveh_ctrl.opendrive.read`)
    is kept on ``args.imported`` for the per-segment findings.
    """
    from . import roads

    given = [f for f, k in _XODR_FLAGS.items()
             if args is not None and getattr(args, k, None) not in (None, False)]
    if value.lower().endswith(".xodr"):
        from . import opendrive

        s_range = getattr(args, "s_range", None)
        try:
            imported = opendrive.read(value, getattr(args, "road_id", None),
                                      getattr(args, "lane", None),
                                      None if s_range is None else tuple(s_range),
                                      allow_gaps=bool(getattr(args, "allow_gaps", False)))
        except LazyVehError as exc:
            raise exc.named({"road_id": "--road-id", "lane_id": "--lane",
                             "s_range": "--s-range"}) from None
        if args is not None:
            args.imported = imported
        return imported.road
    if given:
        raise RoadDefinitionError(f"{given[0]} applies to an OpenDRIVE road (an .xodr "
                                  f"file), got {flag} {value!r}")
    if value in roads.presets():
        return roads.Road.from_preset(value)
    if value.lower().endswith(".toml"):
        return _load("road", flag, value, roads.Road.from_toml)
    raise RoadDefinitionError(f"{flag} must be a preset ({', '.join(roads.presets())}), a "
                              f".toml or an .xodr (OpenDRIVE) file, got {value!r}")


#: The OpenDRIVE flags of every command that takes a road, and their attributes.
_XODR_FLAGS = {"--road-id": "road_id", "--lane": "lane", "--s-range": "s_range",
               "--allow-gaps": "allow_gaps"}


def _add_xodr_flags(p):
    g = p.add_argument_group("OpenDRIVE roads (FILE.xodr)")
    g.add_argument("--road-id", metavar="ID", type=_nonempty,
                   help="the OpenDRIVE road id (default: the file's one road)")
    g.add_argument("--lane", type=int, metavar="ID",
                   help="follow this lane's centre line: > 0 left, < 0 right of the "
                        "reference line, 0 the centre lane (default: the reference line)")
    g.add_argument("--s-range", type=_number, nargs=2, metavar=("S0", "S1"),
                   help="the part of the reference line to import [m] (default: all)")
    g.add_argument("--allow-gaps", action="store_true",
                   help="chain the plan-view pieces across gaps and kinks above the "
                        "tolerance (default: refuse them)")


def _xodr_where(args, segment) -> str:
    """`` (OpenDRIVE <spiral> geometry[2], s = 130 m)`` for an imported road's segment."""
    imported = getattr(args, "imported", None)
    if imported is None or segment is None:
        return ""
    p = imported.piece_of_segment(int(segment))
    return f" (OpenDRIVE <{p.kind}> geometry[{p.geometry}], s = {_fmt(p.s, '.6g')} m)"


def _add_limit_flags(p, whose: str):
    p.add_argument("--ay-max", type=_limit("a_y_max", "m/s^2"), metavar="A",
                   help=f"lateral-acceleration limit of {whose} [m/s^2] (default: 0.5 g = "
                        f"{AY_MAX_DEFAULT:g}, the linear-tire range; a saturating tire's "
                        "steady-state limit, mu g, for a car with one)")
    p.add_argument("--steer-max", type=_limit("delta_max", "deg", degrees=True), metavar="DEG",
                   help=f"steer limit of {whose} [deg] (default: "
                        f"{STEER_MAX_DEFAULT_DEG:g})")
    p.add_argument("--steer-rate-max", type=_limit("delta_rate_max", "deg/s", degrees=True),
                   metavar="DEG_S",
                   help=f"steer-rate limit of {whose} [deg/s] at the road wheels (default: "
                        f"{STEER_RATE_MAX_DEFAULT_DEG:g})")


def _limits(args) -> dict:
    """The feasibility limits given as flags, in SI (degrees converted at once)."""
    out = {}
    if args.ay_max is not None:
        out["a_y_max"] = check_positive("--ay-max", args.ay_max, "m/s^2")
    if args.steer_max is not None:
        out["delta_max"] = math.radians(check_positive("--steer-max", args.steer_max, "deg"))
    if args.steer_rate_max is not None:
        out["delta_rate_max"] = math.radians(
            check_positive("--steer-rate-max", args.steer_rate_max, "deg/s"))
    return out


def _add_speed_flags(p):
    speed = p.add_mutually_exclusive_group(required=True)
    speed.add_argument("--vx", type=_number, metavar="V",
                       help="constant speed [m/s] (no default; or --speed-profile)")
    speed.add_argument("--speed-profile", metavar="limit|FILE.toml", type=_nonempty,
                       help="speed along the road instead of --vx: 'limit' (the fastest "
                            "within --ay-max, --ax-min, --ax-max and --vmax) or a profile "
                            "TOML file ([profile] s = [...] m, v_x = [...] m/s) (no default; "
                            "or --vx)")
    p.add_argument("--ax-min", type=_limit("a_x_min", "m/s^2"), metavar="A",
                   help=f"braking limit of --speed-profile limit, < 0 [m/s^2] (default: "
                        f"{LONGITUDINAL_LIMITS['a_x_min']:g})")
    p.add_argument("--ax-max", type=_limit("a_x_max", "m/s^2"), metavar="A",
                   help=f"driving limit of --speed-profile limit [m/s^2] (default: "
                        f"{LONGITUDINAL_LIMITS['a_x_max']:g})")
    p.add_argument("--vmax", type=_number, metavar="V",
                   help=f"top speed of --speed-profile limit [m/s] (default: "
                        f"{LONGITUDINAL_LIMITS['v_x_max']:g})")


def _speed_from_args(args, car, road):
    """The constant speed [m/s] or the SpeedProfile the flags ask for."""
    from . import speed_profile
    from .plant import check_speed

    shape = {"--ax-min": args.ax_min, "--ax-max": args.ax_max, "--vmax": args.vmax}
    given = [flag for flag, value in shape.items() if value is not None]
    if args.speed_profile is None:
        if given:
            raise SpeedProfileError(f"{', '.join(given)} shape(s) --speed-profile limit; "
                                    "give --speed-profile limit, or drop them")
        return float(check_speed(args.vx, "--vx"))
    if args.speed_profile != "limit":
        if given:
            raise SpeedProfileError(f"{', '.join(given)} shape(s) --speed-profile limit, not "
                                    f"a profile file ({args.speed_profile!r})")
        return _load("speed profile", "--speed-profile", args.speed_profile,
                     speed_profile.SpeedProfile.from_toml)
    given = {"a_y_max": args.ay_max, "a_x_min": args.ax_min, "a_x_max": args.ax_max,
             "v_x_max": args.vmax}
    defaults = {"a_y_max": AY_MAX_DEFAULT, **LONGITUDINAL_LIMITS}
    values = {k: defaults[k] if x is None else x for k, x in given.items()}
    try:
        return speed_profile.limit(car, road, **values)
    except LazyVehError as exc:
        raise exc.named(FLAGS) from None


def _speed_words(speed) -> str:
    if isinstance(speed, float):
        return f"v_x = {_speed(speed)}"
    v = speed.v_x
    return (f"the speed profile {_show(speed.name or '(unnamed)')} "
            f"({_fmt(float(v.min()), '.4g')} to {_fmt(float(v.max()), '.4g')} m/s)")


#: The CLI's flag of each limit of the road check (its findings name them).
_LIMIT_FLAGS = dict(FLAGS, delta_max="--steer-max", delta_rate_max="--steer-rate-max")


def _finding_words(finding) -> str:
    """One road-check finding in the CLI's words: its flags, angles in degrees."""
    return finding.sentence(names=_LIMIT_FLAGS, degrees=True)


def _finding_lines(findings) -> list[str]:
    """The findings in the CLI's words, one line each; many curvature jumps in one line."""
    jumps = [f for f in findings if f.quantity == "curvature_jump"]
    lines = []
    for f in findings:
        if f.quantity != "curvature_jump" or len(jumps) == 1:
            lines.append(_finding_words(f))
        elif f is jumps[0]:
            lines.append(f"{len(jumps):,} joins with curvature jumps; first at s = "
                         f"{_fmt(f.s, '.6g')} m (by {_fmt(f.value, '.6g')} 1/m): the steer "
                         "must step there")
    return lines


def _a_y_limit_words(source: str) -> str:
    """Where the road check's a_y limit came from, as the CLI says it."""
    if source == "a_y_max":
        return "--ay-max"
    if source == "linear tire":
        return "--ay-max, default: the linear tire's range"
    return f"the {source}'s limit; --ay-max overrides"


def _not_feasible(car, road, v, limits, plant=None):
    """``follow``'s refusal of an infeasible road in one line, its reasons summarised.

    The library's message lists every reason (a road of 10,000 joins gives
    9,999); the CLI summarises them and names its own flag.
    """
    from .feasibility import check_feasibility

    rep = check_feasibility(car, road, v, plant=plant, **limits)
    reasons = "; ".join(_finding_lines(rep.findings)) or "see road check"
    return _NotFeasible(
        f"nominal road check: road {_show(road.name)!s} is not feasible at {_speed_words(v)} "
        f"for the controller model {_show(car.name or '(unnamed)')}: {reasons} "
        "(pass --no-check to simulate anyway)")


class _NotFeasible(Exception):
    """A completed check says "not feasible": one line on stderr, exit 3."""


_FOLLOW_UNITS = dict(SIGNAL_UNITS, cross_track_error="m", heading_error="rad", s="m",
                     s_ref="m", kappa_road="1/m", delta_cmd="rad")
_FOLLOW_METRIC_UNITS = {"max_cross_track_error": "m", "rms_cross_track_error": "m",
                        "final_heading_error": "rad", "max_delta": "rad",
                        "max_delta_rate": "rad/s", "max_a_y": "m/s^2",
                        "max_delta_cmd": "rad", "time_at_delta_max": "- (fraction of the run)",
                        "time_at_delta_rate_max": "- (fraction of the run)"}
_ACTUATOR_UNITS = {"T_d": "s", "tau_s": "s", "delta_max": "rad", "delta_rate_max": "rad/s"}
_LIMIT_UNITS = {"a_y_max": "m/s^2", "delta_max": "rad", "delta_rate_max": "rad/s"}


def _limits_text(limits: dict, a_y_source: str) -> str:
    return (f"a_y {_fmt(limits['a_y_max'], '.4g')} m/s^2 ({_a_y_limit_words(a_y_source)}), "
            "--steer-max "
            f"{_fmt(math.degrees(limits['delta_max']), '.4g')} deg, --steer-rate-max "
            f"{_fmt(math.degrees(limits['delta_rate_max']), '.4g')} deg/s")


#: The flags of the LQR's integral action (``follow --feedback lqr --integral``).
_INTEGRAL_FLAGS = {"integral": "--integral", "feedback": "--feedback"}
#: The MPC's flags (``lazyveh-ctrl follow --feedback mpc``): its errors name them.
_MPC_FLAGS = {"horizon": "--horizon", "mpc dt": "--mpc-dt"}


def _mpc_options(args) -> dict:
    """``mpc=MPCOptions(...)`` of ``--horizon``, ``--mpc-dt`` (with ``--feedback mpc`` only)."""
    given = {k: v for k, v in (("horizon", args.horizon), ("dt", args.mpc_dt)) if v is not None}
    if args.feedback != "mpc":
        if given:
            flag = "--horizon" if "horizon" in given else "--mpc-dt"
            raise OptionError(f"{flag} needs --feedback mpc, got --feedback {args.feedback}",
                              argument=flag)
        return {}
    from .mpc import MPCOptions

    return {"mpc": MPCOptions(**given)}


def _cmd_follow(args):
    from .errors import InfeasibleRoadError
    from .follow import LANE_HALF_WIDTH, follow_options, follow_road

    _check_series_flags(args)
    car = _vehicle_from_args(args)
    plant = (_vehicle_file("--plant-vehicle", args.plant_vehicle)
             if args.plant_vehicle is not None else None)
    if args.tire is not None or args.mu is not None:
        plant = _car_with_tire(args, plant or car)
    road = _road_from_arg("--road", args.road, args)
    limits = _limits(args)
    v = _speed_from_args(args, car, road)
    bound = (LANE_HALF_WIDTH if args.lane_half_width is None
             else check_positive("--lane-half-width", args.lane_half_width, "m"))
    # the flags given, over the library's defaults (FollowOptions, feasibility.Limits)
    step = {} if args.dt is None else {"dt": args.dt}
    try:
        run_act = ({} if args.delay is None and args.lag is None
                   else {"actuator": _actuator_from_args(plant or car, args)})
        mpc = _mpc_options(args)
        options = follow_options(law=args.law, check=not args.no_check, **limits, **step,
                                 feedback=None if args.feedback == "none" else args.feedback,
                                 compensate=not args.ignore_actuator, integral=args.integral,
                                 actuator_limits=not args.no_actuator_limits, **run_act, **mpc)
        res = follow_road(car, road, v, plant=plant, options=options)
    except InfeasibleRoadError:
        raise _not_feasible(car, road, v, limits, plant) from None
    except LazyVehError as exc:  # the time step's and the actuator's errors name their flags
        raise exc.named({**{k: FLAGS[k] for k in ("dt", "T_d", "tau_s")},
                         **_MPC_FLAGS, **_INTEGRAL_FLAGS}) from None
    out = res.to_dict()
    nominal = res.feasibility
    i = res.departure(bound)
    left_at = None if i is None else {"time": float(res.time[i]) + 0.0,
                                      "s_ref": float(res.s_ref[i]) + 0.0}
    model_name = car.name or "(unnamed)"
    plant_name = (plant.name or "(unnamed)") if plant is not None else model_name
    out.pop("vehicle", None)
    feasible = bool(out.pop("feasible", nominal.feasible))
    out.pop("warnings", None)
    out.update({
        "controller_model": model_name, "controller_model_source": _vehicle_source(args),
        "plant": plant_name,
        "plant_source": (f"--plant-vehicle {args.plant_vehicle}" if args.plant_vehicle
                         else "the controller model")
                        + (f" with --tire {plant.tire.model}" + (f" --mu {plant.tire.mu:g}"
                                                                  if plant.tire.mu else "")
                           if args.tire is not None or args.mu is not None else ""),
        "plant_tire": (plant or car).tire.model,
        "left_road": left_at is not None, "lane_half_width": bound, "left_road_at": left_at,
        "nominal_road_check": {
            "feasible": feasible, "vehicle": model_name, "enforced": not args.no_check,
            "limits": {k: finite_or_none(x) for k, x in nominal.limits.items()},
            "a_y_limit_source": nominal.a_y_limit_source,
            "warnings": [_finding_words(f) for f in nominal.findings]},
        "units": {"v_x": "m/s", "v_x_samples": "m/s (mean: road length / duration)",
                  "duration": "s", "max_longitudinal_acceleration": "m/s^2 (of |a_x|)",
                  "longitudinal_acceleration": "m/s^2 (signed: braking < 0)",
                  **_FOLLOW_METRIC_UNITS, "preview_time": "s",
                  "lane_half_width": "m", "left_road_at": {"time": "s", "s_ref": "m"},
                  "gain": "LQR gain on e_y [m], e_y_dot [m/s], e_psi [rad], e_psi_dot "
                          "[rad/s]: rad per unit of each",
                  "limits": _LIMIT_UNITS, "actuator": _ACTUATOR_UNITS,
                  "actuator_limits": "'enforced', 'not reached', 'off' or 'reached, not "
                                     "enforced: why'"},
    })
    if res.mpc is not None:
        out["mpc"] = res.mpc.to_dict()
        out["units"]["mpc"] = res.mpc.UNITS
    cols = _columns(res.time, [(n, res.response.outputs[n])
                               for n in res.response.output_labels], _FOLLOW_UNITS)
    if args.series:
        out.update(_series_json(cols))
    if args.csv:
        _write_csv(args.csv, cols)
    if args.plot:
        _plot_follow(res, args.plot, bound)
    if args.csv == STDOUT:
        return
    if args.format == "json":
        _print_json(out)
        return
    print(f"road {_show(road.name or args.road)} at {_speed_words(v)}, law {args.law}, "
          f"feedback {args.feedback}")
    if res.mpc is not None:
        print(f"  MPC: {res.mpc.summary()}")
    print(f"  controller model   {_show(model_name)} ({_vehicle_source(args)}): the "
          "feed-forward and the LQR use it")
    print(f"  plant (simulated)  {_show(plant_name)}: "
          + (f"from {_show(out['plant_source'])}" if plant is not None
             else "the controller model itself (no --plant-vehicle)"))
    state = "feasible" if feasible else "NOT feasible"
    enforced = "" if not args.no_check else " (not enforced: --no-check)"
    print(f"  nominal road check: {state}{enforced}, for the controller model within "
          f"{_limits_text(nominal.limits, nominal.a_y_limit_source)}")
    rows = (("duration", out["duration"], "s"),
            ("mean speed", out["v_x_samples"]["mean"], "m/s"),
            ("max longitudinal acceleration", out["longitudinal_acceleration"]["max"],
             "m/s^2"),
            ("max braking (a_x < 0)", out["longitudinal_acceleration"]["min"], "m/s^2"),
            ("max cross-track error", out["max_cross_track_error"], "m"),
            ("rms cross-track error", out["rms_cross_track_error"], "m"),
            ("final heading error", out["final_heading_error"], "rad"),
            ("max steer", _degrees(out["max_delta"]), "deg"),
            ("max steer rate", _degrees(out["max_delta_rate"]), "deg/s"),
            ("max lateral acceleration", out["max_a_y"], "m/s^2"))
    act = out["actuator"]
    if act is not None:  # the wheel's steer above, the law's command and the limits here
        act = dict(act)
        rows += (("max commanded steer", _degrees(out["max_delta_cmd"]), "deg"),
                 ("time at the steer limit", 100 * out["time_at_delta_max"], "%"),
                 ("time at the steer-rate limit", 100 * out["time_at_delta_rate_max"], "%"))
        print(f"  actuator: delay {_fmt(act['T_d'], 'g')} s, lag {_fmt(act['tau_s'], 'g')} s"
              + ("" if act["delta_max"] is None else
                 f", steer limit {_fmt(_degrees(act['delta_max']), '.4g')} deg")
              + ("" if act["delta_rate_max"] is None else
                 f", rate limit {_fmt(_degrees(act['delta_rate_max']), '.4g')} deg/s")
              + ("; the laws ignore it (--ignore-actuator)" if args.ignore_actuator
                 else "; the laws know it"))
    if args.integral:
        print("  LQR with integral action on the cross-track error (--integral)")
    for label, value, unit in rows:
        print(f"  {label:29s} {'-' if value is None else _fmt(value, '.6g')} {unit}")
    if out["actuator_limits"] == "enforced":
        print("  ON A STEER LIMIT: the run reached --steer-max or --steer-rate-max, which "
              "saturate the actuator (--no-actuator-limits: the ideal one)")
    elif out["actuator_limits"].startswith("reached"):
        print(f"  warning: the run reached a steer limit, {out['actuator_limits'][9:]}")
    if left_at is None:
        print(f"  on the road: max cross-track error within --lane-half-width "
              f"{_fmt(bound, 'g')} m")
    else:
        print(f"  LEFT THE ROAD: cross-track error beyond --lane-half-width {_fmt(bound, 'g')} "
              f"m from t = {_fmt(left_at['time'], '.4g')} s (s_ref = "
              f"{_fmt(left_at['s_ref'], '.5g')} m)")
    for w in _finding_lines(nominal.findings):
        print(f"  warning (nominal road check): {w}")


def _plot_follow(res, path, lane_half_width):
    def draw():
        from .plotting.roads import plot_road_following

        return plot_road_following(res, lane_half_width=lane_half_width).figure

    _save_figure(draw, path)


_ROAD_CHECK_UNITS = {"v_x": "m/s", "road_length": "m", "limiting_segment": {"s": "m"},
                     "v_x_max": "m/s", "max_delta": "rad",
                     "max_delta_rate": "rad/s", "max_a_y": "m/s^2", "max_phi": "rad",
                     "max_curvature_jump": "1/m", "limits": _LIMIT_UNITS,
                     "findings": {"value": "its unit", "limit": "its unit", "s": "m",
                                  "v_x": "m/s"}}


def _road_check_columns(rep) -> dict[str, tuple[np.ndarray, str]]:
    """The samples of a road check as CSV columns, in SI units."""
    cols = {"s": (rep.s, "m"), "kappa": (rep.kappa, "1/m"), "v_x": (rep.v_x_samples, "m/s"),
            "a_y": (rep.a_y, "m/s^2"), "delta": (rep.delta, "rad"),
            "delta_rate": (rep.delta_rate, "rad/s")}
    if rep.phi is not None:  # a banked road: its roll (a_y is relative to the road plane)
        cols["phi"] = (rep.phi, "rad")
    return cols


def _cmd_road_check(args):
    from .feasibility import check_feasibility

    car = _vehicle_from_args(args)
    road = _road_from_arg("FILE", args.file, args)
    v = _speed_from_args(args, car, road)
    rep = check_feasibility(car, road, v, **_limits(args))
    out = rep.to_dict()
    out["warnings"] = [_finding_words(f) for f in rep.findings]
    out["road_length"] = float(road.length)
    if getattr(args, "imported", None) is not None:
        out["opendrive_pieces"] = [p._asdict() for p in args.imported.pieces]
    out["units"] = _ROAD_CHECK_UNITS
    status = 0 if rep.feasible else EXIT_NOT_FEASIBLE
    if args.csv:
        _write_csv(args.csv, _road_check_columns(rep))
        if args.csv == STDOUT:
            return status
    if args.format == "json":
        _print_json(out)
        return status
    lim = rep.limits
    print(f"road {_show(road.name or args.file)} ({_fmt(road.length, '.2f')} m) at "
          f"{_speed_words(v)}, vehicle {_vehicle_label(car, args)}")

    def num(x, spec=".4g"):
        return None if x is None or not math.isfinite(x) else _fmt(x, spec)

    def deg(x):
        return None if x is None or not math.isfinite(x) else _fmt(math.degrees(x), ".4g")

    no_ss = "- (no steady state)"
    rate = ("inf (curvature jump)" if math.isinf(rep.max_delta_rate)
            else deg(rep.max_delta_rate) or no_ss)
    rows = [
        ("highest constant speed", num(rep.v_x_max) or "inf (straight road)", "m/s",
         "by the a_y limit"),
        ("max lateral acceleration", num(rep.max_a_y), "m/s^2",
         f"{_fmt(lim['a_y_max'], '.4g')} ({_a_y_limit_words(rep.a_y_limit_source)})"),
        ("max static steer", deg(rep.max_delta) or no_ss, "deg",
         f"{deg(lim['delta_max'])} (--steer-max)"),
        ("max static steer rate", rate, "deg/s",
         f"{deg(lim['delta_rate_max'])} (--steer-rate-max)"),
        ("needed ICR within the ICR map", "yes" if rep.icr_within_map else
         "- (banked road)" if rep.phi is not None else "no", "", ""),
        ("curvature continuous (G2)", "yes" if rep.curvature_continuous else "no", "", ""),
        ("max curvature jump", num(rep.max_curvature_jump), "1/m", ""),
        (f"closest to a limit ({rep.limiting_quantity})",
         f"s = {_fmt(rep.limiting_s, '.6g')}", "m", f"segment {rep.limiting_segment}"),
    ]
    if rep.phi is not None:  # a banked road: a_y is relative to the road plane
        rows[1] = ("max a_y (road plane)", *rows[1][1:])
        rows.insert(2, ("max road roll |phi|", deg(rep.max_phi), "deg", ""))
    print(f"  {'quantity':30s} {'value':>20s}  {'unit':6s} limit")
    for label, value, unit, limit in rows:
        print(f"  {label:30s} {value:>20s}  {unit:6s} {limit}".rstrip())
    for w in _finding_lines(rep.findings):
        print(f"  warning: {w}")
    if getattr(args, "imported", None) is not None:
        _print_xodr_pieces(args.imported, rep)
    where = "at this speed" if isinstance(v, float) else "along this speed profile"
    print(f"  feasible {where}" if rep.feasible else f"  NOT FEASIBLE {where}")
    return status


def _print_xodr_pieces(imported, rep):
    """Per OpenDRIVE piece: its geometry type, s, segments and the findings in it."""
    print(f"  OpenDRIVE road {imported.road_id}"
          + (f" lane {imported.lane_id}" if imported.lane_id is not None else "")
          + f": {len(imported.pieces)} pieces, max error {_fmt(imported.max_error, '.3g')} m")
    for p in imported.pieces:
        found = [f for f in rep.findings
                 if f.segment is not None and p.first <= f.segment < p.first + p.count]
        words = "; ".join(f"{f.quantity} at s = {_fmt(f.s, '.6g')} m" if f.s is not None
                          else f.quantity for f in found) or "ok"
        how = "exact" if p.exact else f"{p.count} clothoids, error {_fmt(p.error, '.2g')} m"
        print(f"    geometry[{p.geometry}] <{p.kind}> s = {_fmt(p.s, '.6g')} .. "
              f"{_fmt(p.s_end, '.6g')} m ({how}): {words}")


def _cmd_road_export(args):
    road = _road_from_arg("ROAD", args.road, args)
    if not args.to.lower().endswith(".xodr"):
        raise RoadDefinitionError(f"--to must be an .xodr file, got {args.to!r}")
    width = check_positive("--lane-width", args.lane_width, "m")
    path = road.to_opendrive(args.to, lane_width=width)
    print(f"wrote {path} (OpenDRIVE 1.6: road {_show(road.name)}, "
          f"{len(road.segments)} geometries, {_fmt(road.length, '.6g')} m, one "
          f"{_fmt(width, 'g')} m driving lane each way)")
    return 0


def _register_roads(sub):
    p = sub.add_parser(
        "follow", help="follow a road with a steering law (and feedback)",
        description="Drive a road at a constant speed (--vx) or along a speed profile "
                    "(--speed-profile): the steering law uses the "
                    "controller's model (--preset/--vehicle), the simulation the plant "
                    "(--plant-vehicle, default the same car). Before it simulates, the "
                    "nominal road check (road check, on the controller's model, with the "
                    "a_y limit of the plant's tire) must say feasible, unless --no-check; it "
                    "says nothing else about the plant. An unstable run without feedback "
                    "(above an oversteer car's critical speed) ends where it diverges: "
                    "'diverged at t = ... s', exit 3.")
    p.add_argument("--road", required=True, type=_nonempty,
                   help="chapter-road-1, chapter-road-2, s-curve, lane-change, a road TOML file "
                        "or an OpenDRIVE .xodr file (no default)")
    _add_xodr_flags(p)
    _add_speed_flags(p)
    p.add_argument("--law", choices=LAWS, default="static",
                   help="feed-forward steering law: 'static' delta = kappa/S_kappa (eq. 1.40), "
                        "'preview' (the same, looked ahead by the lag), 'inverse' (model "
                        "inversion; the one that runs above an oversteer car's critical "
                        "speed, where there is no steady state) (default: static)")
    p.add_argument("--feedback", choices=[f or "none" for f in FEEDBACKS] + ["mpc"],
                   default="none",
                   help="feedback on the path errors: 'lqr' (gain-scheduled LQR), 'mpc' "
                        "(constrained MPC by OSQP: hard steer angle and rate, soft lane and "
                        "a_y; one linear plant at a constant speed) or 'none' (open loop) "
                        "(default: none)")
    p.add_argument("--horizon", type=int, default=None, metavar="N",
                   help="--feedback mpc: prediction horizon in MPC steps (default: 50)")
    p.add_argument("--mpc-dt", type=_number, default=None, metavar="S",
                   help="--feedback mpc: the MPC's step [s], a whole number of --dt "
                        "steps (default: 0.05)")
    _add_vehicle_flags(p, role="controller's model")
    p.add_argument("--plant-vehicle", metavar="FILE.toml", type=_nonempty,
                   help="simulate this car instead of the controller's model (default: the "
                        "controller's model)")
    _add_tire_flags(p, "the plant (the simulated car); the controller's model stays linear")
    _add_limit_flags(p, "the nominal road check")
    p.add_argument("--no-check", action="store_true",
                   help="simulate even if the nominal road check says not feasible (default: "
                        "check, and exit 3 if not feasible)")
    p.add_argument("--lane-half-width", type=_limit("lane_half_width", "m"), metavar="M",
                   help="the car has left the road when its cross-track error passes this "
                        "bound [m] (default: the library's lazyveh_ctrl.follow.LANE_HALF_WIDTH, "
                        "2 m: half a 3.5 m lane + 0.25 m margin)")
    _add_dt_flag(p, "the run (every join of the road is on its grid too)")
    p.add_argument("--delay", type=_number, metavar="S",
                   help="steering actuator delay T_d [s] of the run (default: the plant's "
                        "[actuator], 0 without it)")
    p.add_argument("--lag", type=_number, metavar="S",
                   help="steering actuator lag tau_s [s] of the run (default: the plant's "
                        "[actuator], 0 without it)")
    p.add_argument("--ignore-actuator", action="store_true",
                   help="the laws ignore the actuator's delay and lag (default: the preview "
                        "and inverse laws and the LQR know them)")
    p.add_argument("--integral", action="store_true",
                   help="--feedback lqr: add integral action on the cross-track error (it "
                        "removes the offset a model error leaves on an arc) (default: none)")
    p.add_argument("--no-actuator-limits", action="store_true",
                   help="--steer-max and --steer-rate-max bound the nominal road check only, "
                        "not the simulated steer: the old ideal actuator (default: they "
                        "saturate the actuator in the run too)")
    _add_format_flag(p, series=True)
    _add_csv_flag(p)
    p.add_argument("--plot", metavar="FILE.png", type=_plot_file,
                   help="write the road, path and ICR figure (png, pdf, svg ...) "
                        "(default: none)")
    p.set_defaults(func=_cmd_follow)

    p = sub.add_parser("road", help="road tools")
    road_sub = p.add_subparsers(dest="road_command", parser_class=_Parser,
                                title="road commands")
    q = road_sub.add_parser(
        "check", help="feasibility of a road at a constant speed or along a speed profile",
        description="Whether a road can be driven at a constant speed (or along a speed "
                    "profile) within the limits of "
                    "the linear model: lateral acceleration, static steer and its rate, "
                    "curvature continuity, and the ICR map. Exit 3 if not feasible.")
    q.add_argument("file", metavar="FILE", type=_nonempty,
                   help="road TOML file, OpenDRIVE .xodr file (each piece's geometry type "
                        "and s shown) or preset name (chapter-road-1, chapter-road-2, "
                        "s-curve, lane-change)")
    _add_xodr_flags(q)
    _add_speed_flags(q)
    _add_vehicle_flags(q)
    _add_limit_flags(q, "the check")
    _add_format_flag(q)
    _add_csv_flag(q, "the road's samples: one row per arc length s, one column per quantity "
                     "(s, kappa, v_x, a_y, the static steer delta and its rate), SI units in "
                     "the header; 'nan' steer above the critical speed, 'inf' rate at a "
                     "curvature jump")
    q.set_defaults(func=_cmd_road_check)
    q = road_sub.add_parser(
        "export", help="write a road as an OpenDRIVE 1.6 file",
        description="Write a road (preset, TOML or OpenDRIVE) as OpenDRIVE 1.6: one road, "
                    "its segments as line, arc and spiral geometries, one driving lane each "
                    "way.")
    q.add_argument("road", metavar="ROAD", type=_nonempty,
                   help="preset name, road TOML file or OpenDRIVE .xodr file")
    q.add_argument("--to", required=True, metavar="FILE.xodr", type=_nonempty,
                   help="the OpenDRIVE file written (no default)")
    q.add_argument("--lane-width", type=_number, default=3.5, metavar="M",
                   help="width of each driving lane [m] (default: 3.5)")
    _add_xodr_flags(q)
    q.set_defaults(func=_cmd_road_export)


# -- reproduce -----------------------------------------------------------------------
def _cmd_reproduce(args):
    from .report import reproduce

    car = _vehicle_from_args(args)
    result = reproduce(car, out=args.out, quick=args.quick,
                       compare_chapter=args.compare_chapter)
    if args.format == "json":
        _print_json(result.summary)
        return
    print(f"wrote {len(result.figures)} figures, numbers.json, report.md and index.html to "
          f"{_show(result.out)} in {result.wall_time:.1f} s")
    for fig in result.figures:
        if fig.skipped:
            print(f"  skipped {fig.file}: {_one_line(fig.skipped)}")
    if result.basis == "car":
        for note in result.speeds.notes:
            print(f"  {note}")
        extra = ["chapter car"] if args.compare_chapter else []
        rows = []
        for row in result.car_rows:
            cells = row.cells()
            rows.append([*cells[:2], *([cells[2] if row.compared else ""] if extra else [])])
        _print_table(["quantity", "this car", *extra], rows,
                     [(">", 22), (">", 28)][:1 + len(extra)])
        return
    verdicts = [r.verdict for r in result.rows]
    print("  " + ", ".join(f"{v}: {verdicts.count(v)}" for v in dict.fromkeys(verdicts)))
    _print_table(["quantity", "chapter", "computed", "rel. diff", " verdict"],
                 [[*row.cells()[:4], f" {row.verdict}"] for row in result.rows],
                 [(">", 16), (">", 20), (">", 10), ("<", 0)])


#: Width of a table's first column (the names; longer ones wrap).
NAME_WIDTH = 58


def _print_table(header, rows, columns) -> None:
    """A table with its names in full: each first cell wrapped to :data:`NAME_WIDTH`.

    The other cells stand on the name's first line, aligned and padded as
    ``columns`` says (``(align, width)`` each); a long name goes on over
    indented lines below, so that no two rows read the same.
    """
    def line(name, cells):
        rest = " ".join(f"{c:{a}{w}s}" for c, (a, w) in zip(cells, columns, strict=True))
        return f"{name:{NAME_WIDTH}s} {rest}".rstrip()

    print(line(header[0], header[1:]))
    for name, *cells in rows:
        first, *more = textwrap.wrap(_show(name), NAME_WIDTH, subsequent_indent="  ",
                                      break_on_hyphens=False) or [""]
        print(line(first, cells))
        for text in more:
            print(text)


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
                   help="coarse run: coarser grids, fewer Monte Carlo samples (default: off, "
                        "the full run)")
    p.add_argument("--compare-chapter", action="store_true",
                   help="for a car other than the chapter's: add a column with the chapter "
                        "car's value of each row (its studies run once more, about 1 s; "
                        "default: off); no effect for the chapter's car")
    _add_format_flag(p)
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("reproduction-docs",
                       help="write the docs' reproduction notes for the chapter's vehicle: "
                            "DOCS/reproduction.md and DOCS/_generated/reproduction_table.rst")
    p.add_argument("docs", metavar="DOCS", type=_nonempty,
                   help="the docs folder (docs/ of the repository)")
    p.set_defaults(func=_cmd_reproduction_docs)


# -- handling diagram (saturating tires) ---------------------------------------------
def _car_with_tire(args, car=None):
    """The vehicle of the flags (or ``car``), its tire law changed by ``--tire`` and ``--mu``."""
    car = _vehicle_from_args(args) if car is None else car
    if args.tire is None and args.mu is None:
        return car
    try:
        return car.replace(tire=car.tire.with_law(args.tire, args.mu))
    except VehicleParameterError as exc:
        raise VehicleParameterError(f"--tire/--mu: {exc}") from None


def _cmd_handling_diagram(args):
    from .nonlinear import handling_diagram
    from .plant import check_speed

    car = _car_with_tire(args)
    v = float(check_speed(args.vx, "--vx"))
    d = handling_diagram(car, v)
    limit = float(d.a_y_limit)
    lib = d.to_dict()
    out = {"vehicle": car.to_dict(), "v_x": v, "tire": car.tire.model,
           "a_y": d.a_y.tolist(), "delta": d.delta.tolist(),
           "delta_minus_l_kappa": d.delta_minus_l_kappa.tolist(),
           "understeer_gradient": d.understeer_gradient.tolist(),
           **{k: lib[k] for k in ("stable", "eigenvalues_real", "eigenvalues_imag")},
           "a_y_limit": limit if math.isfinite(limit) else None,
           "limit_behaviour": d.limit_behaviour,
           "units": {"v_x": "m/s", "a_y": "m/s^2", "delta": "rad",
                     "delta_minus_l_kappa": "rad", "understeer_gradient": "rad/(m/s^2)",
                     "eigenvalues_real": "1/s", "eigenvalues_imag": "1/s",
                     "a_y_limit": "m/s^2"}}
    if args.plot:
        def draw():
            from .plotting.handling import plot_handling_diagram

            return plot_handling_diagram(d).figure

        _save_figure(draw, args.plot)
    if args.format == "json":
        _print_json(out)
        return
    print(f"handling diagram of {_vehicle_label(car, args)}, {car.tire.model} tire, "
          f"v_x = {_fmt(v, '.6g')} m/s")
    print(f"  limit a_y {'-' if out['a_y_limit'] is None else _fmt(limit, '.5g') + ' m/s^2'}"
          f" ({d.limit_behaviour})")
    n_stable = int(np.sum(d.stable))
    print(f"  stable steady states: {n_stable or 'none'} of {d.a_y.size} (stable: both "
          "eigenvalues of the linearisation in Re < 0)" + ("" if n_stable else
                                                          "; every one is unstable"))
    print(f"{'a_y [m/s^2]':>12} {'delta [deg]':>12} {'delta-l*kappa [deg]':>20} "
          f"{'gradient [deg/(m/s^2)]':>23} {'max Re(eig) [1/s]':>18} {'stable':>6}")
    for k in np.linspace(0, d.a_y.size - 1, min(11, d.a_y.size)).astype(int):
        print(f"{_fmt(d.a_y[k], '12.4f')} {_fmt(math.degrees(d.delta[k]), '12.4f')} "
              f"{_fmt(math.degrees(d.delta_minus_l_kappa[k]), '20.4f')} "
              f"{_fmt(math.degrees(d.understeer_gradient[k]), '23.5f')} "
              f"{_fmt(d.eigenvalues[k, 0].real, '18.4f')} {'yes' if d.stable[k] else 'no':>6}")


def _add_tire_flags(p, whose: str):
    from .tires import TIRE_MODELS

    p.add_argument("--tire", choices=TIRE_MODELS,
                   help=f"tire law of {whose} (default: the vehicle's, linear without a "
                        "[tire] table)")
    p.add_argument("--mu", type=_number, metavar="MU",
                   help=f"friction coefficient of the tire law of {whose} [-] (default: the "
                        "vehicle's [tire] mu; needed by fiala and pacejka)")


def _register_tires(sub):
    from .tires import TIRE_MODELS

    p = sub.add_parser(
        "handling-diagram", help="handling diagram with a saturating tire law",
        description="Steady-state steer (delta - l kappa) and understeer gradient against "
                    "lateral acceleration, the limit a_y and whether the car ends in limit "
                    "understeer or oversteer, for the vehicle's tire law or --tire/--mu.")
    _add_vehicle_flags(p)
    p.add_argument("--tire", choices=TIRE_MODELS,
                   help="tire law (default: the vehicle's, linear without a [tire] table)")
    p.add_argument("--mu", type=_number, metavar="MU",
                   help="friction coefficient [-] for fiala or pacejka (default: the "
                        "vehicle's)")
    p.add_argument("--vx", type=_number, default=20.0, metavar="V",
                   help="forward speed [m/s] for the steer angle (default: 20)")
    _add_format_flag(p)
    p.add_argument("--plot", metavar="FILE.png", type=_plot_file,
                   help="write the diagram (png, pdf, svg ...) (default: none)")
    p.set_defaults(func=_cmd_handling_diagram)


def _actuator_from_args(car, args):
    """The loop's actuator: the vehicle's ``[actuator]``, its delay and lag set by the flags."""
    from .actuator import Actuator

    act = car.actuator
    changes = {k: v for k, v in (("T_d", args.delay), ("tau_s", args.lag)) if v is not None}
    return Actuator(**{**act.to_dict(), **changes}) if changes else act


def _cmd_margins(args):
    from .margins import loop_margins
    from .plant import check_speed
    from .steering import lqr_schedule

    car = _vehicle_from_args(args)
    try:
        speeds = np.atleast_1d(check_speed(args.vx, "--vx"))
        act = _actuator_from_args(car, args)
        design = lqr_schedule(car, actuator=None if args.ignore_actuator else act,
                              integral=args.integral)
        m = loop_margins(car, speeds, design=design, actuator=act, pade_order=args.pade_order)
    except LazyVehError as exc:
        raise exc.named(FLAGS) from None
    knows = "ignores the actuator" if args.ignore_actuator else "designed with the actuator"
    knows += ", with integral action" if args.integral else ""
    if args.format == "json":
        _print_json({"vehicle": car.to_dict(), "law": args.law, "feedback": args.feedback,
                     "design": knows, "actuator": act.to_dict(), **m.to_dict()})
        return 0
    print(f"vehicle {_vehicle_label(car, args)}: law {args.law} + {args.feedback} ({knows}); "
          f"actuator T_d = {act.T_d:g} s, tau_s = {act.tau_s:g} s; loop broken at the "
          f"commanded steer, delay as pade order {m.pade_order} in the gain and phase margins")
    print(f"{'v_x [m/s]':>10} {'gain margin':>12} {'phase margin [deg]':>19} "
          f"{'crossover [rad/s]':>18} {'delay margin [s]':>17}  stable")
    for i, v in enumerate(m.v_x):
        gm = "inf" if not np.isfinite(m.gain_margin[i]) else _fmt(m.gain_margin[i], ".4g")
        print(f"{_fmt(v, '10.6g')} {gm:>12} {_fmt(m.phase_margin[i], '19.3f')} "
              f"{_fmt(m.gain_crossover[i], '18.4g')} {_fmt(m.delay_margin[i], '17.4f')}  "
              f"{'yes' if m.stable[i] else 'no'}")
    print("  delay margin: the largest extra delay at the steer, beyond T_d, with the closed "
          "loop stable (exact; < 0: unstable already)")
    return 0


def _register_margins(sub):
    from .actuator import PADE_ORDER

    p = sub.add_parser(
        "margins", help="gain, phase and delay margins of the steering loop",
        description="Gain, phase and delay margins of the LQR steering loop, linearised about "
                    "the road and broken at the commanded steer, with the vehicle's actuator "
                    "([actuator] table) or --delay/--lag, at each speed. The delay margin is "
                    "the largest extra steering delay at which the closed loop stays stable.")
    _add_vehicle_flags(p)
    p.add_argument("--vx", type=_number, nargs="+", metavar="V",
                   default=[5.0, 10.0, 15.0, 20.0, 25.0, 30.0],
                   help="speeds [m/s] (default: 5 10 ... 30)")
    p.add_argument("--law", choices=LAWS, default="inverse",
                   help="feed-forward law; the loop is the feedback's (default: inverse)")
    p.add_argument("--feedback", choices=("lqr",), default="lqr",
                   help="feedback whose loop is broken (default: lqr)")
    p.add_argument("--delay", type=_number, metavar="S",
                   help="actuator delay T_d [s] (default: the vehicle's, 0 without [actuator])")
    p.add_argument("--lag", type=_number, metavar="S",
                   help="actuator lag tau_s [s] (default: the vehicle's, 0 without [actuator])")
    p.add_argument("--ignore-actuator", action="store_true",
                   help="the LQR designed without the actuator (default: designed with it)")
    p.add_argument("--integral", action="store_true",
                   help="the LQR with integral action on the cross-track error (default: "
                        "none)")
    p.add_argument("--pade-order", type=int, default=PADE_ORDER, metavar="N",
                   help=f"Pade order of the delay in the gain and phase margins, 1 to 10 "
                        f"(default: {PADE_ORDER})")
    _add_format_flag(p)
    p.set_defaults(func=_cmd_margins)


# -- test: the proving ground (issue 21) ---------------------------------------------------
#: The flags of ``test`` that set a test's own option: flag attribute -> (library
#: argument, the tests that take it).
_TEST_OPTIONS = {"vx": ("v_x", ("iso7401-step", "iso7401-sine", "iso3888-2", "fmvss126")),
                 "ay": ("a_y", ("iso7401-step", "iso7401-sine")),
                 "radius": ("radius", ("iso4138",)),
                 "steering_ratio": ("steering_ratio", ("iso4138", "fmvss126")),
                 "a_from": ("a_from", ("fmvss126",)),
                 "path": ("path", ("iso3888-2",))}
#: A table prints angles in deg: the unit of each metric that holds rad, as printed.
_DEG_UNITS = {"rad": "deg", "s rad": "s deg", "rad/(m/s^2)": "deg/(m/s^2)"}


def _test_table(res) -> None:
    words = {None: "no verdict (the standard measures, it does not judge)", True: "passed",
             False: "failed"}
    print(f"{res.test}: {res.standard}; vehicle {_show(res.vehicle.name or 'vehicle')}, "
          f"{res.vehicle.tire.model} tire")
    cond = ", ".join(f"{k} = {_fmt(v, '.6g')}" if not isinstance(v, str) else v
                     for k, v in res.conditions.items())
    print(f"  conditions (SI): {cond}")
    if not res.completed:
        print(f"  result: failed, not completed: {_one_line(res.reason)}")
        return
    for m in res.metrics.values():
        deg = m.unit in _DEG_UNITS
        value = math.degrees(m.value) if deg else m.value
        text = "-" if not math.isfinite(value) else _fmt(value, ".6g")
        print(f"  {m.name:<28} {text:>12} {_unit(_DEG_UNITS.get(m.unit, m.unit)):<12} "
              f"{m.description}")
    for v in res.verdicts:
        sign = "<=" if v.kind == "max" else ">="
        unit = "" if v.unit == "1" else f" {v.unit}"
        print(f"  {v.clause}: {v.quantity} {_fmt(v.value, '.4g')} {sign} {_fmt(v.limit, '.4g')}"
              f"{unit}: {'pass' if v.passed else 'FAIL'}"
              + (f" (worst run: {v.where})" if v.where else ""))
    for note in res.notes:
        print(f"  note: {_one_line(note)}")
    print(f"  result: {words[res.passed]}")


def _test_columns(res) -> dict:
    """The CSV of a test: its run's time series, or its steps (ISO 4138)."""
    resp = res.response
    if resp is None:
        cols = {}
        for c in res.curves:
            cols.setdefault("a_y", (np.asarray(c.x), "m/s^2"))
        steer = [c for c in res.curves if c.panel == "steer"][0]
        grad = [c for c in res.curves if c.panel == "gradient"][0]
        cols["delta"] = (np.radians(steer.y), "rad")
        cols["understeer_gradient"] = (np.radians(grad.y), "rad/(m/s^2)")
        return cols
    cols = {"time": (resp.time, "s")}
    if resp.ntraces:
        for k, label in enumerate(resp.trace_labels):
            tag = label.rsplit(" ", 1)[-1]  # "vehicle: sine with dwell 1.5A"
            cols[f"delta_{tag}"] = (resp.inputs["delta"][k], "rad")
            cols[f"r_{tag}"] = (resp.outputs["r"][k], "rad/s")
        return cols
    cols["delta"] = (resp.inputs["delta"], "rad")
    for sig in ("r", "a_y", "beta", "Y"):
        cols[sig] = (resp.outputs[sig], SIGNAL_UNITS[sig])
    return cols


def _suffixed(path: str, name: str, many: bool) -> str:
    """``path``, or with ``_NAME`` before its suffix when several tests write files."""
    if not many or path == STDOUT:
        return path
    p = Path(path)
    return str(p.with_name(f"{p.stem}_{name}{p.suffix}"))


def _cmd_test(args):
    from .proving_ground import missing, run_test

    names = list(PROVING_GROUND_TESTS) if args.name == "all" else [args.name]
    car = _car_with_tire(args)
    skipped = {}
    if args.name == "all":  # a test that needs a dimension the car lacks: said, not run
        for name in [n for n in names if missing(n, car)]:
            names.remove(name)
            skipped[name] = (f"the vehicle has no {', '.join(missing(name, car))} (keys of "
                             "the [vehicle] table)")
    many = len(names) > 1
    if many and args.csv == STDOUT:
        raise _UsageError("lazyveh-ctrl test: argument --csv: '-' (stdout) takes one test, "
                          "not all; give a file name (one file per test)")
    results = []
    for name in names:
        options = {}
        for flag, (arg, takers) in _TEST_OPTIONS.items():
            value = getattr(args, flag)
            if value is None:
                continue
            if name in takers:
                options[arg] = value
            elif not many:
                raise _UsageError(f"lazyveh-ctrl test: argument --{flag.replace('_', '-')}: "
                                  f"{name} takes no {arg}")
        try:
            results.append(run_test(name, car, **options))
        except LazyVehError as exc:
            raise exc.named(FLAGS) from None
    for res in results:
        if args.plot:
            _save_figure(lambda res=res: res.plot().figure,
                         _suffixed(args.plot, res.test, many))
        if args.csv and res.completed:
            _write_csv(_suffixed(args.csv, res.test, many), _test_columns(res))
        elif args.csv == STDOUT:  # no table to say it: the reason on stderr
            print(f"lazyveh-ctrl: {res.test} not completed: {_one_line(res.reason)}",
                  file=sys.stderr)
    failed = any(res.passed is False for res in results)
    if args.format == "json":
        _print_json({"vehicle": car.to_dict(), "tests": [r.to_dict() for r in results],
                     "skipped": skipped, "passed": not failed})
    elif args.csv != STDOUT:
        for res in results:
            _test_table(res)
        for name, why in skipped.items():
            print(f"{name}: skipped: {why}")
    return EXIT_NOT_FEASIBLE if failed else 0


def _register_test(sub):
    p = sub.add_parser(
        "test", help="the standard handling tests: ISO 7401, ISO 4138, ISO 3888-2, FMVSS 126",
        description="Run a standard handling test on the vehicle (its tire law, or --tire/"
                    "--mu): iso7401-step (step steer: response times, overshoots, gains, TB "
                    "factor, the chapter's lag), iso7401-sine (frequency response, closed form "
                    "and sine sweep), iso4138 (steady-state circle: understeer gradient), "
                    "iso3888-2 (double lane change: the footprint through the cones, the "
                    "highest passing entry speed; needs the [vehicle] keys width, "
                    "front_overhang, rear_overhang; all skips it without them), "
                    "fmvss126 (sine with dwell: yaw-rate ratios and lateral displacement, "
                    "with the regulation's verdicts), or all. Exit 3 when a completed test "
                    "fails its standard, or a test cannot be run (no steady state).")
    p.add_argument("name", choices=(*PROVING_GROUND_TESTS, "all"), metavar="NAME",
                   help=f"the test: {', '.join(PROVING_GROUND_TESTS)} or all")
    _add_vehicle_flags(p)
    _add_tire_flags(p, "the vehicle")
    p.add_argument("--vx", type=_number, metavar="V",
                   help="speed [m/s] (default: the standard's 80 km/h = 22.2222); "
                        "iso7401-*, iso3888-2 (entry speed), fmvss126")
    p.add_argument("--ay", type=_number, metavar="A",
                   help="steady-state lateral acceleration of the steer [m/s^2] (default: 4); "
                        "iso7401-*")
    p.add_argument("--radius", type=_number, metavar="R",
                   help="circle radius [m] (default: 100); iso4138")
    p.add_argument("--steering-ratio", type=_number, metavar="N",
                   help="hand-wheel to road-wheel steering ratio [-], 1 to 50, for the "
                        "steering-wheel angles (default: the vehicle's steering_ratio; "
                        "fmvss126 without one: 16); iso4138, fmvss126")
    p.add_argument("--path", choices=ISO3888_2_PATHS,
                   help="the path through the cones: best, the line that asks the least of "
                        "the car at its speed, or s-curves along the lanes' centre lines "
                        "(default: best); iso3888-2")
    p.add_argument("--a-from", choices=FMVSS126_A_FROM,
                   help="the steer A the sine-with-dwell amplitudes are multiples of: ramp, "
                        "the regulation's regression on the slowly increasing steer, or "
                        "steady, the steady-state steer of 0.3 g (default: ramp); fmvss126")
    _add_format_flag(p)
    p.add_argument("--plot", metavar="FILE.png", type=_plot_file,
                   help="write the test's figure (with all: one file per test, the name "
                        "after the stem) (default: none)")
    _add_csv_flag(p, "the test's time series (SI units in the header; iso4138: its steps "
                     "against a_y; with all: one file per test)")
    p.set_defaults(func=_cmd_test)


# -- identify ------------------------------------------------------------------------
#: The flag of each argument of lazyveh_ctrl.identify that ``identify`` gives as is.
IDENTIFY_FLAGS = dict(FLAGS, qss_fraction="--qss-fraction", max_nfev="--max-nfev", fit="--fit",
                      level="--level", speeds="--plan", steer="--plan-steer",
                      duration="--plan-duration", period="--plan-period", dt="--plan-dt")


def _print_identification(ident) -> None:
    pct = f"{ident.level:.0%}"
    print(f"  {ident.method} fit ({ident.dof} degrees of freedom):")
    print(f"  {'parameter':<15} {'estimate':>13} {'std err':>10}  {pct + ' interval':<29} unit")
    for n, v, se, lo, hi, u, d in zip(ident.names, ident.values, ident.stderr, ident.low,
                                      ident.high, ident.units, ident.determined, strict=True):
        interval = f"{_fmt(lo, '.6g')} .. {_fmt(hi, '.6g')}"
        print(f"  {n:<15} {_fmt(v, '13.6g')} {_fmt(se, '10.3g')}  {interval:<29} {u}"
              f"{'' if d else '  (not determined)'}")
    print(f"  verdict: {ident.verdict}")
    if ident.residual_rms:
        print("  residual rms: " + ", ".join(f"{k} {_fmt(v, '.4g')}" for k, v in
                                             ident.residual_rms.items()))


def _identify_plan(args, prior):
    """``identify --plan V ...``: the expected intervals of a drive before driving it."""
    import math

    from . import identify

    if args.log is not None:
        raise _UsageError("lazyveh-ctrl identify: give LOG.csv or --plan, not both")
    fit = args.fit
    try:
        # degrees at the edge: checked as given, then converted
        steer = [math.radians(check_positive("--plan-steer", a, "deg"))
                 for a in args.plan_steer]
        drive = identify.planned_drive(args.plan, steer=steer, duration=args.plan_duration,
                                       period=args.plan_period)
        noise = {"r": math.radians(check_positive("--plan-noise-r", args.plan_noise_r,
                                                  "deg/s"))}
        if args.plan_noise_a_y != 0:  # 0: the planned log has no a_y
            noise["a_y"] = check_positive("--plan-noise-a-y", args.plan_noise_a_y, "m/s^2")
        plan = identify.plan_experiment(prior, drive, fit=fit, dt=args.plan_dt, noise=noise,
                                        steering_ratio=args.steering_ratio, level=args.level)
    except LazyVehError as exc:
        raise exc.named(IDENTIFY_FLAGS) from None
    if args.format == "json":
        _print_json({"plan": [{"v_x": float(m.v_x[0]), "steer": float(np.max(m.delta)),
                               "duration": float(m.time[-1])} for m in drive],
                     "identification": plan.to_dict(),
                     "ratio_correlation": _finite(plan.ratio_correlation)})
        return
    legs = ", ".join(f"{a:g} deg for {d:g} s at {v:g} m/s" for v, a, d in zip(
        args.plan, args.plan_steer * (len(args.plan) if len(args.plan_steer) == 1 else 1),
        args.plan_duration * (len(args.plan) if len(args.plan_duration) == 1 else 1),
        strict=True))
    print(f"identify --plan: steer sines of {legs} (period {args.plan_period:g} s, sampled "
          f"every {args.plan_dt:g} s), prior {_vehicle_label(prior, args)}: what a transient "
          "fit would give (the Fisher information at the prior)")
    _print_identification(plan)
    if "ratio_correlation_bound" in plan.notes:
        print(f"  steering ratio against the stiffness: correlation {plan.ratio_correlation:.3f}"
              f" expected; steady turns at these speeds allow "
              f"{plan.notes['ratio_correlation_bound']:.3f} at the least")


def _finite(x):
    import math

    return float(x) if math.isfinite(x) else None


def _cmd_identify(args):
    from . import identify

    prior = _vehicle_from_args(args)
    if args.plan is not None:
        return _identify_plan(args, prior)
    if args.log is None:
        raise _UsageError("lazyveh-ctrl identify: give LOG.csv (a drive log to fit) or "
                          "--plan V ... (a drive to plan)")
    try:
        log = identify.read_log(args.log, nan="drop" if args.drop_nan else "refuse")
        steady = transient = None
        ratio = args.steering_ratio
        if args.method in ("steady", "both"):
            steady = identify.fit_steady_state(log, prior, qss_fraction=args.qss_fraction,
                                               steering_ratio=ratio, level=args.level)
            if ratio is None and "steering_ratio" in steady.names:
                ratio = steady["steering_ratio"]
        fit = args.fit
        if log.delta is None and args.steering_ratio is None and "steering_ratio" not in fit:
            # an estimated ratio is the transient fit's start, fitted with the rest: its
            # error then shows in the stiffnesses' intervals instead of biasing them
            fit += ",steering_ratio"
        if steady is not None and "delta_0" not in fit:
            low, high = steady.interval("delta_0")
            if not low <= 0.0 <= high:  # an offset the log shows: fitted, not ignored
                fit += ",delta_0"
        if args.method in ("transient", "both"):
            transient = identify.fit_transient(log, prior, fit=fit, steering_ratio=ratio,
                                               level=args.level, max_nfev=args.max_nfev)
    except LazyVehError as exc:
        raise exc.named(IDENTIFY_FLAGS) from None
    final = transient or steady
    if args.out:
        text = identify.vehicle_toml(final)
        _write_output("--out", args.out, lambda fh: fh.write(text.encode()))
    if args.plot:
        _save_figure(lambda: final.plot(log).figure, args.plot)
    if args.format == "json":
        _print_json({"log": log.source, "samples": int(log.time.size),
                     "dropped_rows": log.dropped,
                     "steady": None if steady is None else steady.to_dict(),
                     "transient": None if transient is None else transient.to_dict(),
                     "out": None if args.out is None else str(args.out)})
        return
    print(f"identify {_show(args.log)}: {log.time.size} samples"
          + (f" ({log.dropped} rows with non-finite values dropped)" if log.dropped else "")
          + f", prior {_vehicle_label(prior, args)}")
    for ident in (steady, transient):
        if ident is not None:
            _print_identification(ident)
    if args.out:
        print(f"  wrote {_show(args.out)}: the {final.method} fit's vehicle")


def _register_identify(sub):
    from .identify import FIT_PARAMETERS

    p = sub.add_parser(
        "identify", help="identify a car from a drive log: a vehicle file with intervals",
        description="Fit the car to a drive log (CSV: 'time [s],v_x [m/s],delta [rad],"
                    "r [rad/s]' and optionally 'a_y [m/s^2]', 'v_y [m/s]', 'beta [rad]'; or "
                    "'steering_wheel_angle [rad]' for delta; the headers maneuver --csv and "
                    "follow --csv write): steady (ISO 4138 data reduction on the quasi-steady "
                    "parts: K, the steer offset, the steering ratio), transient (output-error "
                    "fit of C1, C2 ... on the fast engine) or both; estimates with standard "
                    "errors, intervals and an identifiability verdict.",
        epilog=f"{UNITS_HELP}\n\n{EXIT_STATUS}")
    p.add_argument("log", metavar="LOG.csv", type=_nonempty, nargs="?",
                   help="the drive log (CSV); or --plan")
    _add_vehicle_flags(p, "prior vehicle (geometry, mass, start values)")
    p.add_argument("--method", choices=("steady", "transient", "both"), default="both",
                   help="which fit (default: both; the vehicle file is the transient's)")
    p.add_argument("--fit", default="C1,C2", metavar="P,Q,...",
                   help="parameters of the transient fit, comma-separated, of "
                        f"{', '.join(FIT_PARAMETERS)} (default: C1,C2; with --method both "
                        "also delta_0 where the steady fit's interval excludes 0)")
    p.add_argument("--steering-ratio", type=_number, metavar="N",
                   help="steering ratio [-] of a steering_wheel_angle log (default: estimated "
                        "by the steady fit, then fitted with the transient fit's parameters)")
    p.add_argument("--qss-fraction", type=_number, default=0.01, metavar="F",
                   help="fraction [-]: a sample is quasi-steady where the prior's transient "
                        "yaw rate is within F of its peak QSS (default: 0.01)")
    p.add_argument("--level", type=_number, default=0.95, metavar="L",
                   help="confidence level of the intervals [-] (default: 0.95)")
    p.add_argument("--max-nfev", type=int, default=30, metavar="N",
                   help="most evaluations of the transient fit (default: 30)")
    p.add_argument("--drop-nan", action="store_true",
                   help="drop rows with a non-finite value (default: refuse the log)")
    p.add_argument("--out", metavar="CAR.toml", type=_writable_file,
                   help="write the identified vehicle file, estimates in a comment block "
                        "(default: none)")
    p.add_argument("--plot", metavar="FILE.png", type=_plot_file,
                   help="write the log against the fitted and the prior model, and the "
                        "residuals (png, pdf, svg ...) (default: none)")
    plan = p.add_argument_group(
        "plan a drive (instead of LOG.csv)",
        "the intervals, correlations and verdict a transient fit (--fit) would give from a "
        "drive of steer sines at these speeds, before driving it: the Fisher information "
        "at the prior, with the noise of --plan-noise-r and --plan-noise-a-y")
    plan.add_argument("--plan", type=_number, nargs="+", metavar="V",
                      help="the drive's speeds [m/s], one sine each (default: none, fit LOG)")
    plan.add_argument("--plan-steer", type=_number, nargs="+", metavar="DEG", default=[1.7],
                      help="road-wheel steer amplitude [deg] at each speed, or one for all "
                           "(default: 1.7; slow turns need more to separate the steering "
                           "ratio)")
    plan.add_argument("--plan-duration", type=_number, nargs="+", metavar="S", default=[20.0],
                      help="time at each speed [s], or one for all (default: 20)")
    plan.add_argument("--plan-period", type=_number, metavar="S", default=4.0,
                      help="period of the steer sine [s] (default: 4)")
    plan.add_argument("--plan-dt", type=_number, metavar="S", default=0.05,
                      help="sample time of the planned log [s] (default: 0.05)")
    plan.add_argument("--plan-noise-r", type=_number, metavar="DEG/S", default=0.1,
                      help="white noise (one standard deviation) of the logged yaw rate "
                           "[deg/s] (default: 0.1)")
    plan.add_argument("--plan-noise-a-y", type=_number, metavar="A", default=0.05,
                      help="white noise of the logged lateral acceleration [m/s^2]; 0: the "
                           "log has no a_y (default: 0.05)")
    _add_format_flag(p)
    p.set_defaults(func=_cmd_identify)


_COMMANDS = {"transient": _register_transient, "roads": _register_roads,
             "report": _register_report, "tires": _register_tires,
             "margins": _register_margins, "test": _register_test,
             "identify": _register_identify}


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="lazyveh-ctrl",
                     description="Vehicle lateral dynamics: the lazy-vehicle chapter as a "
                                 "toolbox. Units are SI (m, s, rad, kg, N), except steer "
                                 "angles in tables and the steer flags, in deg (see 'units' "
                                 "below). `lazyveh-ctrl COMMAND --help` lists a command's "
                                 "options.")
    parser.add_argument("--version", action="version", version=f"lazyveh-ctrl {__version__}",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, title="commands",
                                metavar="COMMAND")

    p = sub.add_parser(
        "steady-state", help="steady-state responses, handling and poles",
        description="Steady-state responses (gains per rad of steer), handling numbers and "
                    "poles. At or above the critical speed (an oversteer car) there is no "
                    "steady state: the row shows the poles (one >= 0) and the exit status is 3.")
    _add_vehicle_flags(p)
    p.add_argument("--vx", type=_number, nargs="+", metavar="V",
                   help="speeds [m/s] (default: 5 10 ... 30, those below "
                        f"{CRITICAL_FRACTION:g} of the critical speed)")
    _add_format_flag(p)
    _add_csv_flag(p, "the table: one row per speed, one column per quantity (v_x, the "
                     "gains, each pole's real and imaginary part), SI units in the header; "
                     "'nan' for the gains where there is no steady state")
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
        0 on success; 2 on bad input or when stdout cannot be written (one
        line on stderr) or a command given without its sub-command (its usage
        on stderr); 3 when a completed
        check says "not feasible", or when a run diverged (its result on
        stdout: "diverged at t = ... s"); 130 when interrupted (Ctrl-C; one line on
        stderr). An internal failure (a bug) raises, which Python reports
        with a traceback and status 1.
    """
    log, command, stdout = _Warnings(), None, sys.stdout
    try:
        if stdout is None:  # started with stdout closed (``>&-``)
            raise _StdoutError("it is closed")
        sys.stdout = _Stdout(stdout)
        parser = _build_parser()
        try:
            args = parser.parse_args(sys.argv[1:] if argv is None else list(argv))
        except SystemExit as exc:  # --help, --version
            sys.stdout.flush()
            return exc.code if isinstance(exc.code, int) else 0
        if args.func is None:  # no command (or ``road`` alone): the full usage
            print(args.help_parser.format_help(), end="", file=sys.stderr)
            return 2
        command = args.command
        _check_output_flags(args)
        # numpy scalars in a message print as plain numbers (5.0, not np.float64(5.0))
        with warnings.catch_warnings(), plain_numbers():
            warnings.simplefilter("always", LazyVehWarning)
            warnings.showwarning = log.showwarning
            status = _run_command(args)
        sys.stdout.flush()  # a full disk says so here, not at exit
        log.print()
        return status
    except _UsageError as exc:
        return _fail(_one_line(exc), 2)
    except _NotFeasible as exc:
        return _fail(f"lazyveh-ctrl: {_one_line(exc)}", EXIT_NOT_FEASIBLE)
    except LazyVehError as exc:
        return _fail(f"lazyveh-ctrl: error: {_one_line(exc)}", 2)
    except KeyboardInterrupt as exc:
        return _fail(_interrupted(command, exc), 130)
    except _StdoutError as exc:
        # A full disk or a reader gone (``| head``): one line, and Python's own flush
        # at exit kept from reporting it once more.
        # (none when closed; no file descriptor under a test's capture)
        with contextlib.suppress(AttributeError, OSError, ValueError):
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, stdout.fileno())
            os.close(null)
        return _fail(f"lazyveh-ctrl: error: cannot write to stdout: {_one_line(exc)}", 2)
    finally:
        sys.stdout = stdout


#: Exit status of a run that diverged (an unstable car without feedback): its result.
EXIT_DIVERGED = 3


def _run_command(args) -> int:
    """``args.func(args)``; a run that diverged is printed as its result, exit 3.

    A :class:`~lazyveh_ctrl.errors.DivergenceError` is the answer (an unstable
    car grew past the bound); an
    :class:`~lazyveh_ctrl.errors.InputDivergenceError` is a stable car driven
    there by bad input, which ``main`` refuses like any bad input (exit 2).
    """
    from .errors import DivergenceError

    try:
        return args.func(args) or 0
    except DivergenceError as exc:
        if isinstance(exc, LazyVehError):
            raise
        words = (f"diverged at t = {exc.time:.6g} s: {exc.signal} passed the divergence "
                 f"bound {exc.bound:g} {exc.unit} ({_show(exc.label)})"
                 + (f"; {exc.cause}" if exc.cause else ""))
        if getattr(args, "format", None) == "json":
            _print_json({"diverged": True, "time": exc.time, "signal": exc.signal,
                         "bound": exc.bound, "trace": exc.label, "cause": exc.cause,
                         "message": words,
                         "units": {"time": "s", "bound": exc.unit}})
        else:
            print(words)
        return EXIT_DIVERGED


def _fail(line: str, status: int) -> int:
    """Print ``line`` on stderr (if it can be written) and return ``status``."""
    with contextlib.suppress(OSError, ValueError):  # stderr gone too: the status says it
        print(line, file=sys.stderr)
    return status


class _StdoutError(Exception):
    """Standard output cannot be written (closed, a full disk, a broken pipe)."""


class _Stdout:
    r"""Standard output during one command: what it cannot encode escaped, its errors ours.

    A name the stream's encoding cannot write (``café`` on an ASCII stdout,
    ``LANG=C`` without Python's UTF-8 mode) prints with backslash escapes
    (``caf\xe9``), and a failed write (``ENOSPC``, ``EPIPE``) raises
    :class:`_StdoutError`, told apart from the errors of the files a command
    writes.
    """

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            try:
                return self._stream.write(text)
            except UnicodeEncodeError:  # raised before anything is written
                encoding = self._stream.encoding or "ascii"
                return self._stream.write(
                    text.encode(encoding, "backslashreplace").decode(encoding))
        except OSError as exc:
            raise _StdoutError(exc.strerror or str(exc)) from None

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as exc:
            raise _StdoutError(exc.strerror or str(exc)) from None

    def __getattr__(self, name):
        return getattr(self._stream, name)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
