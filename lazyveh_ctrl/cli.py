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


_COMMANDS = {}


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
