r"""``reproduce``: every study of the chapter, its figures and its numbers.

:func:`reproduce` runs the chapter's studies for a vehicle (the chapter's by
default) and writes into one folder

* a figure per chapter figure, Figs. 1.5-1.27, with the figure number in the
  file name (``fig_1_05_inputs_maneuver_1.png`` ...), and beyond-chapter
  figures (pole locus, Bode family, laziness maps, feed-forward laws,
  feedback under mismatch, Monte Carlo);
* ``numbers.json``: every computed quantity, SI units, by name;
* ``report.md`` and a self-contained ``index.html`` (figures embedded) with
  captions and the table **quantity | chapter value | computed | relative
  difference | note** of every number the chapter prints.

The table does not depend on ``quick``: it comes from the closed-form
steady state, the chapter maneuvers on their default 0.01 s grid and the
road runs on their default grid, so :func:`reproduction_table` (no figures)
gives the same rows as a full run. ``docs/reproduction.md`` and
``docs/_generated/reproduction_table.rst`` are generated from it::

    python -m lazyveh_ctrl.report --write-docs

Nothing is tuned to match a printed number: the computed column is what the
library gives, and the note says why it differs (the misprints listed in the
project's ERRATA, claims the model does not reproduce, the conventions used).
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import dataclasses
import html
import json
import math
import sys
import time
import warnings
from collections.abc import Callable
from decimal import Decimal
from pathlib import Path

import numpy as np

from .errors import LazyVehError
from .vehicle import Vehicle

__all__ = [
    "CHAPTER_FIGURES",
    "FigureRecord",
    "ReproductionResult",
    "TableRow",
    "main",
    "render_markdown_page",
    "render_rst_table",
    "reproduce",
    "reproduction_table",
    "write_docs",
]

#: File name of each chapter figure, by figure number.
CHAPTER_FIGURES = {
    "1.5": "fig_1_05_inputs_maneuver_1.png",
    "1.6": "fig_1_06_vy_maneuver_1.png",
    "1.7": "fig_1_07_r_maneuver_1.png",
    "1.8": "fig_1_08_ay_maneuver_1.png",
    "1.9": "fig_1_09_inputs_maneuver_2.png",
    "1.10": "fig_1_10_vy_maneuver_2.png",
    "1.11": "fig_1_11_r_maneuver_2.png",
    "1.12": "fig_1_12_ay_maneuver_2.png",
    "1.13": "fig_1_13_surface_vy.png",
    "1.14": "fig_1_14_surface_r.png",
    "1.15": "fig_1_15_surface_ay.png",
    "1.16": "fig_1_16_merge_surface.png",
    "1.17": "fig_1_17_icr_map.png",
    "1.18": "fig_1_18_tangent_point.png",
    "1.19": "fig_1_19_icr_speed_magnitude.png",
    "1.20": "fig_1_20_icr_speed_rate.png",
    "1.21": "fig_1_21_icr_steer_magnitude.png",
    "1.22": "fig_1_22_icr_steer_rate.png",
    "1.23": "fig_1_23_clothoid.png",
    "1.24": "fig_1_24_road_1.png",
    "1.25": "fig_1_25_road_2.png",
    "1.26": "fig_1_26_sideslip_detail.png",
    "1.27": "fig_1_27_speed_effect_sideslip.png",
}

_SEED = 20240501  # Monte Carlo seed
# Output step of the Monte Carlo runs [s]: the road projection of every sample
# dominates the cost, and at 0.05 s the max errors agree with 0.01 s to 4 digits.
_MC_DT = 0.05
#: Relative half-widths of the Monte Carlo spread.
_MC_SPREAD = {"mass": 0.1, "yaw_inertia": 0.1, "cornering_stiffness_front": 0.15,
              "cornering_stiffness_rear": 0.15}
_ABOUT = 0.25  # "about x" in the chapter is read as within +-25 % of x
_DPI = 90
_DOCS = Path(__file__).resolve().parents[1] / "docs"
_TABLE_START = "<!-- reproduction-table:start -->"
_TABLE_END = "<!-- reproduction-table:end -->"


# -- records -------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class TableRow:
    """One row of the reproduction table.

    Attributes
    ----------
    key : str
        Machine name (also the key in ``numbers.json``).
    quantity : str
        What it is, with the chapter's equation or figure.
    chapter : str
        The value as the chapter prints it (``""`` if it prints none).
    computed : float or None
        What the library gives [``unit``]; None if not computable for the
        vehicle.
    unit : str
        SI unit of ``chapter`` and ``computed``.
    kind : str
        How the two are compared: ``'digits'`` (equal to the printed
        digits), ``'about'`` (within 25 %), ``'bound'`` (computed <=
        chapter), ``'sign'`` (chapter is ``'> 0'``, ``'0'`` or ``'< 0'``),
        ``'misprint'`` (known misprint, see ERRATA) or ``'info'`` (nothing
        printed).
    note : str
        Why they differ, conventions used.
    """

    key: str
    quantity: str
    chapter: str
    computed: float | None
    unit: str
    kind: str
    note: str = ""

    @property
    def chapter_value(self) -> float | None:
        """The printed value as a float, if it is a number."""
        try:
            return float(self.chapter)
        except ValueError:
            return None

    @property
    def relative_difference(self) -> float | None:
        """``(computed - chapter) / |chapter|``; None if undefined."""
        c = self.chapter_value
        if c is None or c == 0 or self.computed is None:
            return None
        return (self.computed - c) / abs(c)

    @property
    def reproduces(self) -> bool | None:
        """Whether the computed value agrees with the printed one (None: nothing to check)."""
        x, c = self.computed, self.chapter_value
        if x is None or self.kind == "info":
            return None
        if self.kind == "misprint":
            return False
        if self.kind == "digits":
            last = Decimal(self.chapter).as_tuple().exponent
            return abs(x - c) <= 0.5 * 10.0 ** last * (1 + 1e-9)
        if self.kind == "about":
            return abs(x - c) <= _ABOUT * abs(c)
        if self.kind == "bound":
            return x <= c
        if self.kind == "sign":
            tol = 1e-9
            return {"> 0": x > tol, "< 0": x < -tol, "0": abs(x) <= tol}[self.chapter]
        raise ValueError(f"unknown row kind {self.kind!r}")

    @property
    def verdict(self) -> str:
        """``'reproduces'``, ``'does not reproduce'``, ``'misprint'`` or ``'computed only'``."""
        if self.computed is None:
            return "not computable"
        if self.kind == "misprint":
            return "misprint"
        ok = self.reproduces
        return "computed only" if ok is None else ("reproduces" if ok else "does not reproduce")

    def cells(self) -> list[str]:
        """The five table cells as text."""
        unit = f" {self.unit}" if self.unit else ""
        chapter = f"{self.chapter}{unit}" if self.chapter else "-"
        computed = "-" if self.computed is None else f"{_fmt(self.computed)}{unit}"
        rel = self.relative_difference
        rel_text = "-" if rel is None else f"{100 * rel:+.3g} %"
        note = f"{self.verdict}." + (f" {self.note}" if self.note else "")
        return [self.quantity, chapter, computed, rel_text, note]

    def to_dict(self) -> dict:
        """JSON-ready row."""
        return {"key": self.key, "quantity": self.quantity, "chapter": self.chapter,
                "computed": _num(self.computed), "unit": self.unit, "kind": self.kind,
                "relative_difference": _num(self.relative_difference),
                "verdict": self.verdict, "note": self.note}


@dataclasses.dataclass(frozen=True)
class FigureRecord:
    """A figure written by :func:`reproduce`.

    Attributes
    ----------
    file : str
        File name inside the output folder.
    caption : str
        What it shows.
    chapter : str or None
        Chapter figure number (``'1.5'`` ...), None for beyond-chapter figures.
    skipped : str
        Empty, or why the study could not run for this vehicle (the file then
        holds that message).
    """

    file: str
    caption: str
    chapter: str | None
    skipped: str = ""

    def to_dict(self) -> dict:
        """JSON-ready record."""
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class ReproductionResult:
    """Outcome of :func:`reproduce`.

    Attributes
    ----------
    out : pathlib.Path
        Output folder.
    vehicle : Vehicle
    quick : bool
    figures : list of FigureRecord
    rows : list of TableRow
    numbers : dict
        Everything in ``numbers.json``.
    wall_time : float
        Seconds spent in :func:`reproduce`.
    """

    out: Path
    vehicle: Vehicle
    quick: bool
    figures: list
    rows: list
    numbers: dict
    wall_time: float

    def summary(self) -> dict:
        """JSON-ready summary: output folder, figures, table rows, wall time."""
        return {"out": str(self.out), "vehicle": self.vehicle.name, "quick": self.quick,
                "figures": [f.file for f in self.figures],
                "skipped": {f.file: f.skipped for f in self.figures if f.skipped},
                "table": [r.to_dict() for r in self.rows],
                "wall_time": self.wall_time}


# -- helpers -----------------------------------------------------------------
def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _fmt(x: float) -> str:
    if x == 0:
        return "0"
    if abs(x) >= 1e4:
        return f"{x:.0f}"
    return f"{x:.5g}"


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return _num(obj)
    return obj


class _Skip(Exception):
    """A study that cannot run for this vehicle (carries the reason)."""


def _attempt(fn: Callable, log: list, what: str):
    """Run ``fn``; a bad-input error of the library becomes None plus a log entry."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            value = fn()
        except LazyVehError as exc:
            log.append(f"{what}: {exc}")
            value = None
    for w in caught:
        log.append(f"{what}: warning: {w.message}")
    return value


# -- the studies behind the table -------------------------------------------
def _studies(vehicle: Vehicle, log: list) -> dict:
    """Run the studies whose numbers go into the table (independent of ``quick``)."""
    from . import maneuvers, roads
    from .core.model import force_coefficients
    from .follow import follow_road
    from .laziness import compare_qss
    from .plant import handling, steady_state_gains

    st: dict = {"vehicle": vehicle}
    st["handling"] = handling(vehicle)
    st["gains"] = {v: _attempt(lambda v=v: steady_state_gains(vehicle, v), log,
                               f"steady state at {v:g} m/s") for v in (10.0, 15.0, 20.0, 25.0)}
    st["coefficients"] = {k: float(np.asarray(c)) for k, c in
                          force_coefficients(vehicle.params, 1.0).items()}
    st["m1"] = _attempt(lambda: maneuvers.chapter_speed_ramp(vehicle), log, "maneuver 1")
    st["m2"] = _attempt(lambda: maneuvers.chapter_steer_ramp(vehicle), log, "maneuver 2")
    st["cmp1"] = st["m1"] and _attempt(lambda: compare_qss(vehicle, st["m1"]), log,
                                       "maneuver 1 QSS comparison")
    st["cmp2"] = st["m2"] and _attempt(lambda: compare_qss(vehicle, st["m2"]), log,
                                       "maneuver 2 QSS comparison")
    st["pairs"] = _attempt(lambda: maneuvers.scenario_pairs(vehicle), log, "scenario pairs")
    st["road1_construction"] = roads.chapter_construction(1)
    st["road2_construction"] = roads.chapter_construction(2)
    st["road1"], st["road2"] = roads.chapter_road_1(), roads.chapter_road_2()

    def run(road, v, **kw):
        return _attempt(lambda: follow_road(vehicle, road, v, check=False, **kw), log,
                        f"{road.name} at {v:g} m/s ({kw or 'static'})")

    st["follow1"] = run(st["road1"], 20.0)
    st["follow1_body"] = run(st["road1"], 20.0, initial_heading="body")
    st["follow2"] = run(st["road2"], 22.0)
    st["speed_effect"] = {v: run(st["road1"], v) for v in (10.0, 15.0, 20.0)}
    return st


def _rows(st: dict) -> list[TableRow]:
    """The reproduction table from the studies."""
    car: Vehicle = st["vehicle"]
    chapter_car = car == Vehicle.from_preset("chapter")
    other = "" if chapter_car else " The printed value is for the chapter's vehicle."
    rows: list[TableRow] = []

    def add(key, quantity, chapter, computed, unit, kind, note=""):
        rows.append(TableRow(key, quantity, chapter, _num(computed), unit, kind,
                             (note + other).strip()))

    g = st["gains"]

    def gain(v, i):
        return None if g[v] is None else float(g[v][i])

    # steady-state responses
    add("S_a_25", "S_a1 at v_x = 25 m/s, eq. (1.71)", "136.36", gain(25.0, 3), "m/s^2/rad",
        "digits")
    add("S_a_20", "S_a1 at v_x = 20 m/s, eq. (1.74)", "104.35", gain(20.0, 3), "m/s^2/rad",
        "digits")
    add("S_y_10", "S_y0 at v_x = 10 m/s, eq. (1.72)", "2.94", gain(10.0, 0), "m/s/rad",
        "digits")
    add("S_r_10", "S_r0 at v_x = 10 m/s, eq. (1.73)", "3.53", gain(10.0, 1), "1/s", "digits")
    # force-system coefficients at v_x = 1 m/s (C_r and D_r scale with 1/v_x)
    c = st["coefficients"]
    add("C_r_times_vx", "C_r v_x, eq. (1.56)", "-30000", c["C_r"], "N", "misprint",
        "The chapter's own (1.7) gives C_r = (-a1 C_a1 + a2 C_a2)/v_x = +30000/v_x; "
        "(1.62)-(1.66) are right only with the + sign (ERRATA).")
    add("C_beta", "C_beta, eq. (1.57)", "-120000", c["C_beta"], "N/rad", "digits")
    add("C_delta", "C_delta, eq. (1.58)", "60000", c["C_delta"], "N/rad", "digits")
    add("D_r_times_vx", "D_r v_x, eq. (1.59)", "-195000", c["D_r"], "N m", "digits")
    add("D_beta", "D_beta, eq. (1.60)", "30000", c["D_beta"], "N m/rad", "digits")
    add("D_delta", "D_delta, eq. (1.61)", "60000", c["D_delta"], "N m/rad", "digits")
    # characteristic numbers: the constants of (1.62)-(1.66)
    h = st["handling"]
    k = h.stability_factor
    add("inverse_K", "1/K, the 750 of eqs. (1.62)-(1.66)", "750", 1.0 / k if k else None,
        "m^2/s^2", "digits", "K = m/l^2 (a2/C_a1 - a1/C_a2), eq. (1.31).")
    add("inverse_K_l", "1/(K l), the 300 of eqs. (1.63), (1.65), (1.66)", "300",
        1.0 / (k * car.wheelbase) if k else None, "m/s^2", "digits")
    vt = h.tangent_speed
    add("tangent_speed_squared", "v_t^2, the 225 of eqs. (1.62), (1.64)", "225",
        None if vt is None else vt**2, "m^2/s^2", "digits")
    add("tangent_speed", "tangent speed, zero side slip (Sect. 1.3.2, Fig. 1.27)", "15", vt,
        "m/s", "digits", "Speed where S_beta = 0 (handling().tangent_speed).")
    add("characteristic_speed", "characteristic speed sqrt(1/K)", "", h.characteristic_speed,
        "m/s", "info", "Not printed; follows from the 750 of (1.62).")
    add("stability_factor", "stability factor K, eq. (1.31)", "", k, "s^2/m^2", "info")
    add("a_y_max", "a_y,max = 0.5 g (Sect. 1.3)", "4.91", 0.5 * 9.81, "m/s^2", "digits")
    # maneuver set-ups
    m1, m2 = st["m1"], st["m2"]
    d1 = None if m1 is None else float(m1.delta[0])
    x01 = None if m1 is None else m1.initial_state(car)
    add("m1_delta", "Maneuver 1 steer delta, eq. (1.71)", "0.036", d1, "rad", "digits",
        "delta = a_y,max / S_a(25 m/s); the simulation uses the exact value, not 0.036.")
    add("m1_delta_deg", "Maneuver 1 steer delta in degrees, eq. (1.71)", "2.06",
        None if d1 is None else math.degrees(d1), "deg", "digits")
    add("m1_ramp_time", "Maneuver 1 ramp time 10 -> 25 m/s at 7.5 m/s^2", "2",
        None if m1 is None else float(m1.time[1] - m1.time[0]), "s", "digits")
    add("m1_v_y0", "Maneuver 1 initial v_y0 = S_y0 delta, eq. (1.72)", "0.11",
        None if x01 is None else float(x01[0]), "m/s", "digits")
    add("m1_r0", "Maneuver 1 initial r_0 = S_r0 delta, eq. (1.73)", "0.13",
        None if x01 is None else float(x01[1]), "rad/s", "digits")
    d2 = None if m2 is None else float(m2.delta[-1])
    x02 = None if m2 is None else m2.initial_state(car)
    add("m2_delta_1", "Maneuver 2 final steer delta_1, eq. (1.74)", "0.047", d2, "rad",
        "digits")
    add("m2_delta_1_deg", "Maneuver 2 delta_1 in degrees, eq. (1.74)", "2.70",
        None if d2 is None else math.degrees(d2), "deg", "digits")
    add("m2_t_1", "Maneuver 2 ramp end t_1 at 1 deg/s, eq. (1.75)", "2.7",
        None if m2 is None else float(m2.time[1]), "s", "digits")
    add("m2_v_y0", "Maneuver 2 initial v_y0, eq. (1.76)", "0",
        None if x02 is None else float(x02[0]), "m/s", "digits",
        "The text says the initial state is the steady state 'at delta_1'; the formulas "
        "use delta_0 = 0, and so does the library (ERRATA).")
    add("m2_r0", "Maneuver 2 initial r_0, eq. (1.77)", "0",
        None if x02 is None else float(x02[1]), "rad/s", "digits")
    pairs = st["pairs"]
    add("fig_1_19_ramp_time", "Fig. 1.19 second scenario: 10 -> 30 m/s at 7.5 m/s^2", "2.7",
        None if pairs is None else float(pairs["fig_1_19"][1].time[1]), "s", "digits",
        "20 m/s at 7.5 m/s^2 takes 8/3 s; 2.7 is that rounded.")
    # claims about the transient responses
    c1, c2 = st["cmp1"], st["cmp2"]
    if c1 is not None:
        t = np.asarray(c1.transient.time)
        acc = t <= m1.time[1] + 1e-9
        err = np.abs(c1["a_y"].error)
        ay_all, ay_acc = float(np.nanmax(err)), float(np.nanmax(err[acc]))
        ay_rel = c1["a_y"].max_rel_error
        vy_lag, vy_lag_an = c1["v_y"].lag_ls, c1["v_y"].lag_analytic
        r_tmax = c1["r"].t_of_max
    else:
        ay_all = ay_acc = ay_rel = vy_lag = vy_lag_an = r_tmax = None
    conv = ("Transient by the fast engine from the steady state at t = 0 (eqs. 1.72-1.73), "
            "QSS = S(v_x(t)) delta at each sample, error = transient - QSS.")
    add("m1_ay_error_acceleration", "Maneuver 1 max |a_y error| while accelerating "
        "(0-2 s), Fig. 1.8", "0.2", ay_acc, "m/s^2", "bound",
        "The chapter says the deviation 'does not exceed 0.2 m/s^2'. " + conv)
    add("m1_ay_error_max", "Maneuver 1 max |a_y error| over the maneuver, Fig. 1.8", "0.2",
        ay_all, "m/s^2", "bound",
        f"Largest at t = {_fmt(c1['a_y'].t_of_max) if c1 else '-'} s, in the deceleration. "
        + conv)
    add("m1_ay_error_relative", "Maneuver 1 max |a_y error| / max QSS a_y, Fig. 1.8", "0.04",
        ay_rel, "", "about", "The chapter: 'around 4% of the maximum acceleration'.")
    add("m1_vy_shift", "Maneuver 1 time shift of v_y, Fig. 1.6", "0.2", vy_lag, "s", "about",
        "Least-squares shift tau minimising sum (v_y(t) - v_y,QSS(t - tau))^2 over the whole "
        f"maneuver (compare_qss lag_ls); the adiabatic estimate gives "
        f"{_fmt(vy_lag_an) if vy_lag_an is not None else '-'} s.")
    add("m1_r_error_time", "Maneuver 1 time of the max r error, Fig. 1.7", "2", r_tmax, "s",
        "about", "The chapter: 'around t = 2 right at the end of transition'.")
    if c2 is not None:
        add("m2_vy_lag", "Maneuver 2 lag of v_y behind QSS, Fig. 1.10", "", c2["v_y"].lag_ls,
            "s", "info", "Not printed; the chapter only says v_y agrees less.")
        add("m2_ay_error_max", "Maneuver 2 max |a_y error|, Fig. 1.12", "",
            c2["a_y"].max_abs_error, "m/s^2", "info")
    # road constructions
    c_1, p_1 = st["road1_construction"], _printed(1)
    exact = ("Exact value from a = 200 m, R1 = 160 m, R2 = 80 m (chapter_construction(1)); "
             "the road is built from it, not from the rounded print (ERRATA).")
    for key, label, unit in (("t1", "Road 1 t1, eq. (1.85)", ""),
                             ("t2", "Road 1 t2, eq. (1.85)", ""),
                             ("theta1", "Road 1 theta1, eq. (1.86)", "rad"),
                             ("theta2", "Road 1 theta2, eq. (1.86)", "rad"),
                             ("X_O1", "Road 1 X_O1, eq. (1.89)", "m"),
                             ("Y_O1", "Road 1 Y_O1, eq. (1.89)", "m"),
                             ("X_O2", "Road 1 X_O2, eq. (1.90)", "m"),
                             ("Y_O2", "Road 1 Y_O2, eq. (1.90)", "m"),
                             ("alpha0", "Road 1 alpha0, eq. (1.95)", "rad"),
                             ("beta0", "Road 1 beta0, eq. (1.96)", "rad")):
        add(f"road1_{key}", label, _printed_text(p_1[key]), c_1[key], unit, "digits", exact)
    c_2, p_2 = st["road2_construction"], _printed(2)

    def road2(key, label, unit, kind, note=""):
        add(f"road2_{key}", label, _printed_text(p_2[key]), c_2[key], unit, kind, note)

    road2("t_end", "Road 2 clothoid end t, eq. (1.100)", "", "digits",
          "t = a/(pi R) = 2/pi exactly; the road uses 2/pi, not 0.64 (ERRATA).")
    road2("X_O", "Road 2 circle centre X, eq. (1.102)", "m", "misprint",
          "63.13 is the clothoid's own centre of curvature at t = 0.64 (radius 99.47 m); "
          "with R = 100 m the centre follows from the clothoid end at t = 2/pi (ERRATA).")
    road2("Y_O", "Road 2 circle centre Y, eq. (1.103)", "m", "misprint",
          "See the X row (ERRATA).")
    road2("phi_0", "Road 2 circle start angle, eq. (1.102)", "rad", "digits",
          "-0.93 is the start angle, so the angle must be 2(t - t_end) + phi_0; with "
          "2t - 0.93 as printed the road jumps by about 119 m (ERRATA).")
    road2("t_circle_end", "Road 2 circle end t, eq. (1.102)", "", "digits")
    road2("t_line", "Road 2 exit clothoid end t, eq. (1.104)", "", "digits")
    road2("X_end", "Road 2 exit line start X, eqs. (1.104)-(1.106)", "m", "misprint",
          "X_end = 2 X_O of the circle centre; 126.25 = 2 x 63.13 carries the centre's "
          "misprint, and X = 200t + 126.25 must be X_end + 200(t - t_line) (ERRATA).")
    # path following
    f1, f1b, f2 = st["follow1"], st["follow1_body"], st["follow2"]
    ct_conv = ("Static law delta = kappa(v_x t)/S_kappa(v_x) on the exact road; cross-track "
               "error = distance of the mass centre from the nearest road point (searched "
               "around s = v_x t), max over the run.")
    add("road1_max_error", "Road 1 max path error, static law at 20 m/s (Fig. 1.24)", "1",
        None if f1 is None else f1.max_cross_track_error, "m", "about",
        "Start on the road with the velocity tangent to it (initial_heading='course'); with "
        f"the body axis on the tangent instead ('body') it is "
        f"{_fmt(f1b.max_cross_track_error) if f1b is not None else '-'} m. Road 1 at 20 m/s "
        "needs a_y = 20^2/80 = 5.0 m/s^2 on the R2 arc, above the chapter's 4.91 m/s^2 "
        "limit. " + ct_conv)
    add("road2_max_error", "Road 2 max path error, static law at 22 m/s (Fig. 1.25)", "1.5",
        None if f2 is None else f2.max_cross_track_error, "m", "about",
        "Road 2 starts straight, so both initial-heading conventions agree. The static law "
        "ignores the lag of the path curvature behind the steer; the preview and inverse "
        "laws (beyond-chapter figure) remove most of the error. " + ct_conv)
    r2 = c_2["R"]
    add("road2_a_c", "Road 2 a_c = v_x^2/R at 22 m/s (Sect. 1.3.4)", "4.84", 22.0**2 / r2,
        "m/s^2", "digits")
    add("road2_max_a_y", "Road 2 max |a_y| of the run at 22 m/s", "4.91",
        None if f2 is None else f2.max_lateral_acceleration, "m/s^2", "bound",
        "The chapter: a_c 'is below the limit of 4.91 m/s^2'.")
    se = st["speed_effect"]
    for v, sign in ((10.0, "> 0"), (15.0, "0"), (20.0, "< 0")):
        res = se[v]
        beta = None
        if res is not None:
            beta = float(np.asarray(res.response.outputs["beta"])[-1])
            if sign == "0" and abs(beta) < 1e-9:
                beta = 0.0
        add(f"road1_beta_end_{v:g}", f"Road 1 side slip on the R2 arc at {v:g} m/s (Fig. 1.27)",
            sign, beta, "rad", "sign", "Side slip at the end of the run (steady on the arc).")
    dev = {v: None if se[v] is None else _icr_deviation_end(se[v]) for v in se}
    least = None
    if all(d is not None for d in dev.values()):
        least = dev[15.0] - min(dev[10.0], dev[20.0])
    add("road1_icr_deviation_least_at_15",
        "Road 1 ICR deviation from the road centre, least at the zero-side-slip speed "
        "(Fig. 1.27): deviation(15 m/s) - min(deviation(10), deviation(20))", "< 0", least,
        "m", "sign",
        "Deviation |(X_0, Y_0) - road centre| at the end of the run on the R2 arc: "
        + ", ".join(f"{_fmt(d)} m at {v:g} m/s" for v, d in dev.items() if d is not None)
        + ". By eqs. (1.48)-(1.49) the steady-state ICR is the centre of the car's own path "
        "circle (to O(beta^2)), so the deviation measures how far that circle is off the "
        "road's, i.e. the path error the transient left, not the side slip; it grows with "
        "speed here.")
    return rows


def _icr_deviation_end(res) -> float:
    """Distance of the global ICR from the road's centre of curvature at the end [m]."""
    x0, y0 = (np.asarray(a, dtype=float) for a in res.icr_path)
    xc, yc = (np.asarray(a, dtype=float) for a in res.road_centers)
    d = np.hypot(x0 - xc, y0 - yc)
    finite = np.isfinite(d)
    return float(d[finite][-1]) if finite.any() else None


def _printed(which: int) -> dict:
    from .roads import CHAPTER_PRINTED

    return CHAPTER_PRINTED[which]


def _printed_text(x: float) -> str:
    return f"{float(x):g}"


def _study_numbers(st: dict) -> dict:
    """Every computed quantity of the table studies, by name, SI units."""
    h = st["handling"]
    out = {
        "handling": {"stability_factor": h.stability_factor,
                     "steer_behaviour": h.steer_behaviour,
                     "characteristic_speed": h.characteristic_speed,
                     "critical_speed": h.critical_speed,
                     "critical_speed_closed_form": h.critical_speed_closed_form,
                     "tangent_speed": h.tangent_speed,
                     "units": {"stability_factor": "s^2/m^2", "speeds": "m/s"}},
        "steady_state_gains": {
            f"{v:g}": (None if s is None else dict(zip(
                ("S_y", "S_r", "S_beta", "S_a", "S_kappa"), np.asarray(s).tolist(),
                strict=True))) for v, s in st["gains"].items()},
        "steady_state_gains_units": {"S_y": "m/s/rad", "S_r": "1/s", "S_beta": "1",
                                     "S_a": "m/s^2/rad", "S_kappa": "1/(m rad)",
                                     "keys": "v_x [m/s]"},
        "force_coefficients_at_1_m_per_s": st["coefficients"],
        "road1_construction": st["road1_construction"],
        "road2_construction": st["road2_construction"],
    }
    for key, name in (("m1", "maneuver_1"), ("m2", "maneuver_2")):
        m = st[key]
        if m is not None:
            out[name] = {"time": m.time, "v_x": m.v_x, "delta": m.delta,
                         "initial_state": dict(zip(("v_y", "r", "X", "Y", "psi"),
                                                   m.initial_state(st["vehicle"]).tolist(),
                                                   strict=True))}
    for key, name in (("cmp1", "maneuver_1_qss"), ("cmp2", "maneuver_2_qss")):
        if st[key] is not None:
            out[name] = st[key].summary()
    for key in ("follow1", "follow1_body", "follow2"):
        if st[key] is not None:
            out[key] = st[key].to_dict()
    out["speed_effect_road1"] = {f"{v:g}": None if r is None else r.to_dict()
                                 for v, r in st["speed_effect"].items()}
    return out


def reproduction_table(vehicle: Vehicle | None = None) -> list[TableRow]:
    """The reproduction table alone (no figures), as :func:`reproduce` writes it.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default the chapter's.

    Returns
    -------
    list of TableRow
    """
    vehicle = Vehicle.from_preset("chapter") if vehicle is None else vehicle
    return _rows(_studies(vehicle, []))


# -- figures ----------------------------------------------------------------------
def _speed_top(vehicle: Vehicle, top: float) -> float:
    from .plant import handling

    v_c = handling(vehicle).critical_speed
    return top if v_c is None else min(top, 0.95 * v_c)


def _figure_jobs(st: dict, quick: bool, numbers: dict, log: list) -> list:
    """``(file, caption, chapter, draw)`` for every figure; ``draw()`` returns a Figure."""
    import matplotlib.pyplot as plt

    from . import plotting, steering
    from .follow import follow_road
    from .laziness import compare_qss, laziness_map
    from .maps import icr_map, steady_state_map
    from .plotting import roads as road_plots
    from .simulation import simulate

    car: Vehicle = st["vehicle"]
    jobs = []

    def job(file, caption, chapter=None):
        def deco(fn):
            jobs.append((file, caption, chapter, fn))
            return fn
        return deco

    def need(obj, what):
        if obj is None:
            raise _Skip(f"{what} could not be computed for this vehicle")
        return obj

    # Figs. 1.5-1.12: the two chapter maneuvers
    for n, (key, cmp_key, label) in enumerate((("m1", "cmp1", "maneuver 1"),
                                               ("m2", "cmp2", "maneuver 2"))):
        base = 5 + 4 * n
        what = ("v_x 10 -> 25 -> 10 m/s at constant delta (eq. 1.71)" if n == 0
                else "delta 0 -> delta_1 at 1 deg/s at 20 m/s (eq. 1.74)")

        @job(CHAPTER_FIGURES[f"1.{base}"], f"Steer and speed inputs of {label}: {what}.",
             f"1.{base}")
        def _inputs(key=key, label=label):
            return plotting.plot_maneuver_inputs(need(st[key], label)).figure

        for k, (sig, sig_label) in enumerate((("v_y", "v_y"), ("r", "r"), ("a_y", "a_y"))):
            num = base + 1 + k

            @job(CHAPTER_FIGURES[f"1.{num}"],
                 f"QSS against transient {sig_label} in {label}, with the error "
                 "(transient - QSS).", f"1.{num}")
            def _cmp(cmp_key=cmp_key, sig=sig, label=label):
                return plotting.plot_qss_comparison(need(st[cmp_key], label), sig).figure

    # Figs. 1.13-1.16: steady-state surfaces
    n_grid = 11 if quick else 31
    top = _speed_top(car, 30.0)
    v_grid = np.linspace(min(5.0, 0.5 * top), top, n_grid)
    d_grid = np.radians(np.linspace(0.0, 3.0, n_grid))

    def surface_map():
        if "surface_map" not in st:
            st["surface_map"] = steady_state_map(car, v_grid, d_grid)
        return st["surface_map"]

    def pair_responses():
        if "pair_responses" not in st:
            pairs = need(st["pairs"], "the scenario pairs")
            st["pair_responses"] = {name: [simulate(car, m) for m in ms]
                                    for name, ms in pairs.items()}
        return st["pair_responses"]

    for sig, num, label in (("v_y", "1.13", "v_y"), ("r", "1.14", "r"), ("a_y", "1.15", "a_y")):
        @job(CHAPTER_FIGURES[num],
             f"Steady-state surface map of {label} over (v_x, delta), with the transient "
             "responses of Fig. 1.16's scenarios: 10 -> 25 m/s at delta of eq. (1.71) in 2 s "
             "and 4 s (blue), 0 -> delta_1 at 20 m/s in 1 s and 2 s (red).", num)
        def _surface(sig=sig):
            pairs = need(st["pairs"], "the scenario pairs")
            resp = pair_responses()
            traj = []
            for name, colour in (("fig_1_16_speed", ("tab:blue", "navy")),
                                 ("fig_1_16_steer", ("tab:red", "darkred"))):
                for m, r, col in zip(pairs[name], resp[name], colour, strict=True):
                    traj.append({"v_x": r.inputs[0], "delta": r.inputs[1],
                                 "value": r.outputs[sig], "label": m.description or m.name,
                                 "color": col})
            fig = plt.figure(figsize=(7.5, 6.5))
            ax = fig.add_subplot(projection="3d")
            plotting.plot_surface_map(surface_map(), sig, ax=ax, trajectories=traj)
            ax.legend(loc="upper left", fontsize="small")
            return fig

    @job(CHAPTER_FIGURES["1.16"],
         "The merge of Fig. 1.16 (delta 3 -> 0 deg while v_x 10 -> 30 m/s in 3 s): its "
         "transient v_y, r and a_y over the steady-state surfaces.", "1.16")
    def _merge():
        from . import maneuvers

        m = maneuvers.chapter_merge(car)
        r = simulate(car, m)
        cmp = compare_qss(car, m, r)
        numbers["merge_qss"] = cmp.summary()
        fig = plt.figure(figsize=(13, 4.2))
        for i, sig in enumerate(("v_y", "r", "a_y")):
            ax = fig.add_subplot(1, 3, i + 1, projection="3d")
            plotting.plot_surface_map(surface_map(), sig, ax=ax, trajectories=[
                {"v_x": r.inputs[0], "delta": r.inputs[1], "value": r.outputs[sig],
                 "label": "merge", "color": "tab:red"}])
        return fig

    # Figs. 1.17-1.22: ICR map and the scenario pairs on it
    v_icr = np.arange(5.0, top + 1e-9, 5.0 if quick else 2.5)
    d_icr = np.radians(np.linspace(0.5, 3.0, 6 if quick else 11))

    def the_icr_map():
        if "icr_map" not in st:
            st["icr_map"] = icr_map(car, v_icr, d_icr)
        return st["icr_map"]

    @job(CHAPTER_FIGURES["1.17"], "ICR map: steady-state ICR (x_0, y_0) in the body frame, "
         "eqs. (1.78)-(1.79); black lines constant v_x, green lines constant delta.", "1.17")
    def _icr():
        return plotting.plot_icr_map(the_icr_map()).figure

    @job(CHAPTER_FIGURES["1.18"], "Tangent point x_0 against speed: on the rear axle at low "
         "speed, at the mass centre at the tangent speed.", "1.18")
    def _tangent():
        return plotting.plot_tangent_point(car, np.linspace(0.2, top, 200)).figure

    pair_text = {
        "1.19": ("fig_1_19", "effect of the magnitude of Delta v_x at constant delta = 2 deg "
                 "(10 -> 25 m/s in 2 s, 10 -> 30 m/s in 8/3 s)"),
        "1.20": ("fig_1_20", "effect of the rate Delta v_x/Delta t at delta = 2 deg "
                 "(10 -> 25 m/s in 2 s and in 1 s)"),
        "1.21": ("fig_1_21", "effect of the magnitude of Delta delta at v_x = 20 m/s "
                 "(1 -> 2 deg in 1 s, 1 -> 3 deg in 2 s)"),
        "1.22": ("fig_1_22", "effect of the rate Delta delta/Delta t at v_x = 20 m/s "
                 "(1 -> 2 deg in 1 s and in 0.5 s)"),
    }
    for num, (name, text) in pair_text.items():
        @job(CHAPTER_FIGURES[num], f"Transient ICR paths over the ICR map: {text}.", num)
        def _pair(name=name):
            pairs = need(st["pairs"], "the scenario pairs")
            resp = pair_responses()[name]
            paths = []
            stats = {}
            for m, r, col in zip(pairs[name], resp, ("tab:blue", "tab:red"), strict=True):
                x0, y0 = np.asarray(r.outputs["x_0"]), np.asarray(r.outputs["y_0"])
                ok = np.isfinite(x0) & np.isfinite(y0)
                paths.append({"x_0": x0[ok], "y_0": y0[ok], "label": m.description,
                              "color": col})
                stats[m.description] = compare_qss(car, m, r).summary()
            numbers.setdefault("scenario_pairs_qss", {})[name] = stats
            return plotting.plot_icr_map(the_icr_map(), paths=paths).figure

    # Figs. 1.23-1.27: roads
    @job(CHAPTER_FIGURES["1.23"], "Euler spiral (clothoid) of eqs. (1.80)-(1.81), a = 200 m, "
         "-5 < t < 5.", "1.23")
    def _clothoid():
        return road_plots.plot_clothoid(200.0, (-5.0, 5.0)).figure

    @job(CHAPTER_FIGURES["1.24"], "Road 1 at 20 m/s with the static law delta = "
         "kappa/S_kappa: road, path, road centres of curvature and global ICR.", "1.24")
    def _road1():
        return road_plots.plot_road_following(need(st["follow1"], "road 1 at 20 m/s")).figure

    @job(CHAPTER_FIGURES["1.25"], "Road 2 at 22 m/s with the static law: road, path, road "
         "centres of curvature and global ICR.", "1.25")
    def _road2():
        return road_plots.plot_road_following(need(st["follow2"], "road 2 at 22 m/s")).figure

    @job(CHAPTER_FIGURES["1.26"], "Side slip on road 1 at 20 m/s, exaggerated 10x: road "
         "tangent, body heading and velocity, radii to the road centre and the ICR.", "1.26")
    def _detail():
        fig, ax = plt.subplots(figsize=(6, 6))
        road_plots.plot_sideslip_detail(need(st["follow1"], "road 1 at 20 m/s"), ax=ax)
        return fig

    @job(CHAPTER_FIGURES["1.27"], "Road 1 at 10, 15 and 20 m/s: side slip and distance of "
         "the global ICR from the road centre of curvature.", "1.27")
    def _speed_effect():
        runs = [need(r, f"road 1 at {v:g} m/s") for v, r in st["speed_effect"].items()]
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
        road_plots.plot_speed_effect(runs, axes=axes)
        return fig

    # beyond the chapter
    @job("extra_steady_state_responses.png", "Steady-state responses S_y, S_r, S_beta, S_a, "
         "S_kappa against speed (eqs. 1.62-1.66 for the chapter car).")
    def _ss():
        return plotting.plot_steady_state_responses(car).figure

    @job("extra_pole_locus.png", "Pole locus of the lateral plant (1.14) over speed.")
    def _poles():
        v = np.linspace(1.0, 60.0, 80 if quick else 300)
        res = plotting.plot_pole_locus(car, None if not quick else v)
        return res.figure

    @job("extra_bode_family.png", "Bode family delta -> r at 10-30 m/s (python-control "
         "bode_plot on the LPV family).")
    def _bode():
        speeds = [v for v in (10.0, 15.0, 20.0, 25.0, 30.0) if v <= _speed_top(car, 30.0)]
        return plotting.plot_bode_family(car, speeds, "r").figure

    for kind in ("steer", "speed"):
        @job(f"extra_laziness_map_{kind}.png",
             f"Laziness map of {kind} ramps: max |a_y - a_y,QSS| and the time it exceeds "
             "1 % of a_y,max, over ramp magnitude x rate (the claims of Figs. 1.19-1.22 as "
             "numbers).")
        def _lmap(kind=kind):
            kw = {}
            if quick:
                kw = ({"magnitudes": np.radians([1.0, 2.0]), "rates": np.radians([1.0, 4.0])}
                      if kind == "steer" else {"magnitudes": [10.0, 20.0],
                                               "rates": [4.0, 15.0]})
            lm = laziness_map(car, kind, **kw)
            numbers.setdefault("laziness_maps", {})[kind] = {
                "magnitudes": lm.magnitudes, "rates": lm.rates, "signal": lm.signal,
                "max_error": lm.max_error, "deviation_time": lm.deviation_time,
                "threshold": lm.threshold, "claims": lm.claims(),
                "units": {"magnitudes": "rad" if kind == "steer" else "m/s",
                          "rates": "rad/s" if kind == "steer" else "m/s^2",
                          "max_error": "m/s^2", "deviation_time": "s"}}
            return plotting.plot_laziness_map(lm).figure

    @job("extra_feedforward_laws.png", "Feed-forward laws compared on the nominal plant: "
         "cross-track error of the static (chapter), preview and inverse laws on road 1 at "
         "20 m/s and road 2 at 22 m/s.")
    def _laws():
        fig, axes = plt.subplots(2, 1, figsize=(8, 7))
        out = {}
        for ax, (road, v) in zip(axes, ((st["road1"], 20.0), (st["road2"], 22.0)),
                                 strict=True):
            runs = [follow_road(car, road, v, law=law, check=False)
                    for law in ("static", "preview", "inverse")]
            out[road.name] = {r.law: r.to_dict() for r in runs}
            road_plots.plot_cross_track_error(runs, ax=ax)
            ax.set_title(f"{road.name} at {v:g} m/s")
        numbers["feedforward_laws"] = out
        fig.tight_layout()
        return fig

    def design():
        if "design" not in st:
            st["design"] = steering.lqr_schedule(car)
        return st["design"]

    mismatch = {"cornering_stiffness_front": 1.2 * car.cornering_stiffness_front,
                "cornering_stiffness_rear": 0.8 * car.cornering_stiffness_rear}

    @job("extra_feedback_mismatch.png", "Feedback under mismatch on road 2 at 22 m/s: the "
         "plant has C_a1 20 % high and C_a2 20 % low; static and inverse feed-forward alone "
         "and with the scheduled LQR on the path errors.")
    def _mismatch():
        plant = car.replace(**mismatch, name=f"{car.name or 'vehicle'} mismatched")
        road = st["road2"]
        runs = [follow_road(car, road, 22.0, law=law, feedback=fb, plant=plant, check=False,
                            design=design() if fb else None)
                for law in ("static", "inverse") for fb in (None, "lqr")]
        numbers["feedback_mismatch"] = {"plant": plant.to_dict(),
                                        "runs": [r.to_dict() for r in runs]}
        fig, axes = plt.subplots(2, 1, figsize=(8, 7))
        road_plots.plot_cross_track_error(runs[0::2], ax=axes[0])
        axes[0].set_title("feed-forward alone")
        road_plots.plot_cross_track_error(runs[1::2], ax=axes[1])
        axes[1].set_title("feed-forward + LQR")
        fig.tight_layout()
        return fig

    n_mc = 16 if quick else 100
    robust = _robustness_sweep()
    how = ("lazyveh_ctrl.robustness.sweep" if robust is not None else
           "a seeded batch of follow_road plants per controller")

    @job("extra_monte_carlo.png", f"Monte Carlo ({n_mc} plants, seed {_SEED}, {how}): max "
         "cross-track error on road 2 at 22 m/s with m, I_z uniform +-10 % and C_a1, C_a2 "
         f"uniform +-15 %, static law alone and with LQR, sampled every {_MC_DT:g} s.")
    def _mc():
        res = {}
        for fb in (None, "lqr"):
            kw = {"road": st["road2"], "v_x": 22.0, "law": "static", "feedback": fb,
                  "check": False, "dt": _MC_DT}
            if fb:
                kw["design"] = design()
            name = "static" + (" + lqr" if fb else "")
            if robust is not None:
                res[name] = robust("follow", car, spread=_MC_SPREAD, n=n_mc, seed=_SEED,
                                   **kw).column("max_cross_track_error")
            else:
                res[name] = np.asarray(follow_road(car, plant=_mc_plants(car, n_mc),
                                                   **kw).max_cross_track_error)
        numbers["monte_carlo"] = {
            "n": n_mc, "seed": _SEED, "method": how, "unit": "m", "dt": _MC_DT,
            "spread": _MC_SPREAD,
            **{k: {"mean": float(np.mean(e)), "p95": float(np.percentile(e, 95)),
                   "max": float(np.max(e)), "samples": e} for k, e in res.items()}}
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for ax, (k, e) in zip(axes, res.items(), strict=True):
            ax.hist(e, bins=max(5, n_mc // 10), color="tab:blue" if "lqr" not in k
                    else "tab:green")
            ax.set_title(f"{k}: mean {np.mean(e):.3g} m, max {np.max(e):.3g} m")
            ax.set_xlabel("max cross-track error [m]")
            ax.set_ylabel("plants")
        fig.tight_layout()
        return fig

    return jobs


def _mc_plants(car: Vehicle, n: int) -> list[Vehicle]:
    """Seeded plants, each field uniform in nominal * [1 - w, 1 + w] (w of _MC_SPREAD)."""
    rng = np.random.default_rng(_SEED)
    u = rng.uniform(-1.0, 1.0, size=(n, len(_MC_SPREAD)))
    return [car.replace(name=f"sample {i}", **{f: getattr(car, f) * (1.0 + w * x)
                                               for (f, w), x in zip(_MC_SPREAD.items(), row,
                                                                    strict=True)})
            for i, row in enumerate(u)]


def _robustness_sweep():
    try:
        from .robustness import sweep
    except ImportError:
        return None
    return sweep


def _placeholder(message: str):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 2))
    ax.axis("off")
    ax.text(0.5, 0.5, "not available for this vehicle:\n" + message, ha="center",
            va="center", wrap=True, fontsize=9)
    return fig


# -- writers ------------------------------------------------------------------------
_HEADER = ["quantity", "chapter value", "computed", "relative difference", "note"]


def _md_table(rows: list[TableRow]) -> str:
    def cell(x):
        return x.replace("|", "\\|")

    lines = ["| " + " | ".join(_HEADER) + " |", "|" + "---|" * len(_HEADER)]
    lines += ["| " + " | ".join(cell(c) for c in r.cells()) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def render_rst_table(rows: list[TableRow]) -> str:
    """The table as a reST ``list-table`` fragment (no section title).

    Parameters
    ----------
    rows : list of TableRow

    Returns
    -------
    str
    """
    def cell(x):
        return x.replace("*", r"\*").replace("`", r"\`").replace("|", r"\|")

    out = [".. list-table::", "   :header-rows: 1", "   :widths: 26 12 14 10 38", ""]
    for cells in [_HEADER] + [r.cells() for r in rows]:
        out.append(f"   * - {cell(cells[0])}")
        out += [f"     - {cell(c)}" for c in cells[1:]]
    return "\n".join(out) + "\n"


def _verdict_lists(rows: list[TableRow]) -> str:
    groups: dict[str, list[str]] = {}
    for r in rows:
        groups.setdefault(r.verdict, []).append(r.quantity)
    parts = []
    for verdict in ("reproduces", "does not reproduce", "misprint", "computed only",
                    "not computable"):
        if verdict in groups:
            parts.append(f"- **{verdict}** ({len(groups[verdict])}): "
                         + "; ".join(groups[verdict]) + ".")
    return "\n".join(parts) + "\n"


_PAGE_INTRO = """\
# Reproduction notes

This page is generated; do not edit it by hand. Regenerate it (and
`docs/_generated/reproduction_table.rst`) with

    python -m lazyveh_ctrl.report --write-docs

`tests/test_report.py` recomputes the table and fails if this page is out of
date. The same table, with the figures, is in `report.md` and `index.html`
written by `lazyveh-ctrl reproduce`.

The computed column is what the library gives for the chapter's vehicle
(m = 1000 kg, a1 = 1 m, a2 = 1.5 m, I_z = 1650 kg m^2, C_a1 = C_a2 =
60 000 N/rad). Nothing is tuned to hit a printed number. The verdict that
opens each note is decided as follows:

- **reproduces**: equal to the printed digits (half a unit of the last
  printed digit), or, for the chapter's "about x" claims, within 25 % of x,
  or, for bounds, within the bound, or, for signs, of the printed sign;
- **does not reproduce**: otherwise; the note says under which conventions
  the number was computed;
- **misprint**: the printed number does not follow from the chapter's own
  equations (the project's ERRATA); the library keeps the computed value;
- **computed only**: the chapter prints no number for it.

Conventions. Maneuvers start in the steady state of their first inputs at
the origin with heading 0 (eqs. 1.72-1.73, 1.76-1.77) and are simulated
with the exact-discretisation engine on a 0.01 s grid holding every
breakpoint; QSS is S(v_x(t)) delta(t). Roads are built from the exact
construction values. Road following runs at constant speed with the
reference point at s = v_x t; the car starts on the road in the steady state
of the initial curvature with its velocity tangent to the road; the
cross-track error is the distance of the mass centre from the nearest road
point (searched around s = v_x t), left positive.
"""


def render_markdown_page(rows: list[TableRow]) -> str:
    """The whole ``docs/reproduction.md`` page for a table.

    Parameters
    ----------
    rows : list of TableRow

    Returns
    -------
    str
    """
    return (_PAGE_INTRO + "\n## Verdicts\n\n" + _verdict_lists(rows) + "\n## The table\n\n"
            + _TABLE_START + "\n" + _md_table(rows) + _TABLE_END + "\n")


def write_docs(rows: list[TableRow] | None = None, docs: Path | str = _DOCS) -> list[Path]:
    """Write ``docs/reproduction.md`` and ``docs/_generated/reproduction_table.rst``.

    Parameters
    ----------
    rows : list of TableRow, optional
        Default :func:`reproduction_table` of the chapter vehicle.
    docs : path
        The docs folder.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    rows = reproduction_table() if rows is None else rows
    docs = Path(docs)
    (docs / "_generated").mkdir(parents=True, exist_ok=True)
    md, rst = docs / "reproduction.md", docs / "_generated" / "reproduction_table.rst"
    md.write_text(render_markdown_page(rows), encoding="utf-8")
    rst.write_text(render_rst_table(rows), encoding="utf-8")
    return [md, rst]


def _write_report(out: Path, car: Vehicle, figures: list, rows: list, numbers: dict,
                  quick: bool, wall: float) -> None:
    title = f"lazyveh-ctrl reproduction report: {car.name or 'vehicle'}"
    mode = "quick (coarse grids, few Monte Carlo samples)" if quick else "full"
    md = [f"# {title}", "",
          f"Mode: {mode}. Wall time {wall:.1f} s. Every number is in `numbers.json` (SI).",
          "", "## The chapter's numbers", "", _md_table(rows), "## Verdicts", "",
          _verdict_lists(rows), "## Figures", ""]
    for f in figures:
        head = f"Fig. {f.chapter}" if f.chapter else "Beyond the chapter"
        skip = f" *Not available for this vehicle: {f.skipped}*" if f.skipped else ""
        md += [f"### {head}: {f.file}", "", f"![{f.file}]({f.file})", "",
               f"{f.caption}{skip}", ""]
    log = numbers.get("log", [])
    if log:
        md += ["## Log", ""] + [f"- {line}" for line in log] + [""]
    (out / "report.md").write_text("\n".join(md), encoding="utf-8")

    esc = html.escape
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>{esc(title)}</title><style>"
             "body{font-family:sans-serif;max-width:70em;margin:auto;padding:1em}"
             "table{border-collapse:collapse;font-size:0.85em}"
             "td,th{border:1px solid #bbb;padding:3px 6px;vertical-align:top}"
             "figure{margin:2em 0}img{max-width:100%}"
             ".bad{background:#fde8e8}.ok{background:#eaf7ea}.mis{background:#fff4d6}"
             "</style></head><body>",
             f"<h1>{esc(title)}</h1><p>Mode: {esc(mode)}. Wall time {wall:.1f} s. Every "
             "number is in <a href='numbers.json'>numbers.json</a> (SI).</p>",
             "<h2>The chapter's numbers</h2><table><tr>"
             + "".join(f"<th>{esc(h)}</th>" for h in _HEADER) + "</tr>"]
    css = {"reproduces": "ok", "does not reproduce": "bad", "misprint": "mis"}
    for r in rows:
        parts.append(f"<tr class='{css.get(r.verdict, '')}'>"
                     + "".join(f"<td>{esc(c)}</td>" for c in r.cells()) + "</tr>")
    parts.append("</table><h2>Figures</h2>")
    for f in figures:
        data = base64.b64encode((out / f.file).read_bytes()).decode("ascii")
        head = f"Fig. {f.chapter}" if f.chapter else "Beyond the chapter"
        skip = f" <em>Not available for this vehicle: {esc(f.skipped)}</em>" if f.skipped \
            else ""
        parts.append(f"<figure id='{esc(f.file)}'><img alt='{esc(f.file)}' "
                     f"src='data:image/png;base64,{data}'><figcaption><b>{esc(head)}</b> "
                     f"(<a href='{esc(f.file)}'>{esc(f.file)}</a>): {esc(f.caption)}{skip}"
                     "</figcaption></figure>")
    if log:
        parts.append("<h2>Log</h2><ul>" + "".join(f"<li>{esc(x)}</li>" for x in log)
                     + "</ul>")
    parts.append("</body></html>")
    (out / "index.html").write_text("\n".join(parts), encoding="utf-8")


# -- the entry point ------------------------------------------------------------------
def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, OSError, ValueError):  # no isatty, or a closed stream
        return False


class _Progress:
    """Stage progress of :func:`reproduce` on ``stream``: a tqdm bar, lines or nothing.

    ``mode`` is ``"bar"``, ``"lines"`` or ``None`` (silent). The number of
    stages is known up front, so the bar moves from the first stage; in
    ``"lines"`` mode each finished stage prints one flushed line
    ``reproduce: [i/n] name (stage time, total elapsed)``.
    """

    def __init__(self, total: int, mode: str | None, stream):
        self.total, self.mode, self.stream = total, mode, stream
        self.done = 0
        self._start = time.perf_counter()
        self._bar = None
        if mode == "bar":
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc="reproduce", unit="stage", file=stream)

    @contextlib.contextmanager
    def stage(self, name: str):
        if self._bar is not None:
            self._bar.set_postfix_str(name)
        began = time.perf_counter()
        yield
        now = time.perf_counter()
        self.done += 1
        if self._bar is not None:
            self._bar.update(1)
        elif self.mode == "lines":
            print(f"reproduce: [{self.done}/{self.total}] {name} ({now - began:.1f} s, "
                  f"{now - self._start:.1f} s total)", file=self.stream, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def reproduce(vehicle: Vehicle | None = None, out: str | Path = "lazyveh-report",
              quick: bool = False, progress: bool | None = None) -> ReproductionResult:
    """Run every study of the chapter and write figures, numbers and the report.

    Parameters
    ----------
    vehicle : Vehicle, optional
        The car; default the chapter's (``Vehicle.from_preset("chapter")``).
    out : path
        Output folder, created if missing; existing files of the same name
        are overwritten.
    quick : bool
        Coarse run: coarser map grids, smaller laziness maps, 16 Monte Carlo
        samples instead of 100. The table is the same.
    progress : bool or None, optional
        Progress on stderr, stage by stage: the table studies, each figure,
        then writing ``numbers.json``, ``report.md`` and ``index.html``
        (stage ``report files``); the number of stages is known from the
        start. ``None`` (default) chooses: a tqdm bar when stderr is a
        terminal, otherwise (logs, CI) one plain line per finished stage,
        flushed at once, with the stage count, the stage's time and the
        total elapsed time, e.g.
        ``reproduce: [4/33] fig_1_07_r_maneuver_1.png (2.4 s, 10.3 s total)``.
        ``True`` forces the tqdm bar, ``False`` prints nothing.

    Returns
    -------
    ReproductionResult

    Raises
    ------
    OSError
        If the output folder cannot be written.

    Notes
    -----
    A study that cannot run for the vehicle (e.g. a speed above its critical
    speed) raises one of the library's bad-input errors; the figure is then
    written as a placeholder naming the reason, the table cell is ``-`` and
    the reason is logged in ``numbers.json``. Any other exception is a real
    failure and propagates. Figures use the Agg backend.
    """
    import matplotlib
    import matplotlib.pyplot as plt

    start = time.perf_counter()
    car = Vehicle.from_preset("chapter") if vehicle is None else vehicle
    if not isinstance(car, Vehicle):
        raise TypeError(f"vehicle must be a Vehicle or None, got {type(vehicle).__name__}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stream = sys.stderr
    if progress is None:
        mode = "bar" if _isatty(stream) else "lines"
    else:
        mode = "bar" if progress else None
    log: list[str] = []
    numbers: dict = {}
    # The figure jobs read the studies from ``st`` only when they draw, so the
    # list (and with it the stage count) is known before the studies run.
    st: dict = {"vehicle": car}
    jobs = _figure_jobs(st, quick, numbers, log)
    stages = _Progress(1 + len(jobs) + 1, mode, stream)
    previous = matplotlib.get_backend()
    plt.switch_backend("Agg")
    try:
        with stages.stage("studies"):
            st.update(_studies(car, log))
            rows = _rows(st)
        figures = []
        for file, caption, chapter, draw in jobs:
            with stages.stage(file):
                skipped = ""
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    try:
                        fig = draw()
                    except (_Skip, LazyVehError) as exc:
                        skipped = str(exc)
                        log.append(f"{file}: skipped: {exc}")
                        fig = _placeholder(skipped)
                log.extend(f"{file}: warning: {w.message}" for w in caught)
                fig.savefig(out / file, dpi=_DPI, bbox_inches="tight")
                plt.close(fig)
                figures.append(FigureRecord(file, caption, chapter, skipped))
        with stages.stage("report files"):
            wall = time.perf_counter() - start
            numbers = {
                "vehicle": car.to_dict(),
                "quick": quick,
                "wall_time": wall,
                "units": "SI (m, s, rad, kg, N) unless a field says otherwise",
                "table": [r.to_dict() for r in rows],
                "figures": [f.to_dict() for f in figures],
                "studies": _study_numbers(st),
                **numbers,
                "log": log,
            }
            numbers = _jsonable(numbers)
            (out / "numbers.json").write_text(
                json.dumps(numbers, indent=1, allow_nan=False), encoding="utf-8")
            _write_report(out, car, figures, rows, numbers, quick, wall)
    finally:
        stages.close()
        plt.close("all")
        try:
            plt.switch_backend(previous)
        except Exception:  # noqa: BLE001 - an unusable previous backend is not our failure
            pass
    return ReproductionResult(out, car, quick, figures, rows, numbers, wall)


def main(argv=None) -> int:
    """``python -m lazyveh_ctrl.report --write-docs``: regenerate the docs table.

    Parameters
    ----------
    argv : list of str, optional

    Returns
    -------
    int
        Exit status.
    """
    parser = argparse.ArgumentParser(prog="python -m lazyveh_ctrl.report",
                                     description="Write the reproduction notes of the docs.")
    parser.add_argument("--write-docs", action="store_true",
                        help="write docs/reproduction.md and "
                             "docs/_generated/reproduction_table.rst")
    parser.add_argument("--docs", default=str(_DOCS), help="docs folder (default: %(default)s)")
    args = parser.parse_args(argv)
    if not args.write_docs:
        parser.print_help()
        return 0
    for path in write_docs(docs=args.docs):
        print(path)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
