"""The reproduction table: one row per printed number, each read from one study.

:data:`ROWS` lists the rows in table order; each names its study (see
:mod:`lazyveh_ctrl.report.studies`) and how to read the computed value from
it: a key of the study's mapping, or a function of its value. The quantity,
the printed value, its unit, the kind of comparison and the note come from
the data file (:func:`~lazyveh_ctrl.report.printed.chapter_printed`); a
note's ``{name}`` fields are filled from the study's mapping. A row whose
study failed is *skipped*, with the reason.

The table does not depend on ``quick``: no study it reads takes it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping

import numpy as np

from ..core.conventions import finite_or_none
from ..vehicle import Vehicle
from .printed import Printed, agrees, chapter_printed
from .studies import Results

__all__ = ["ROWS", "VERDICTS", "Row", "TableRow", "format_number", "reproduction_table",
           "table"]

#: Verdicts of a row, in the order the report lists them.
VERDICTS = ("reproduces", "does not reproduce", "misprint", "computed only",
            "not computable", "skipped")
_OTHER_CAR = "The printed value is for the chapter's vehicle."


def format_number(x: float | None) -> str:
    """A number as the table shows it: 5 significant digits, ``'-'`` for None."""
    if x is None:
        return "-"
    if x == 0:
        return "0"
    if abs(x) >= 1e4:
        return f"{x:.0f}"
    return f"{x:.5g}"


@dataclasses.dataclass(frozen=True)
class Row:
    """How a table row is computed.

    Attributes
    ----------
    key : str
        Key of the row in the data file (and in ``numbers.json``).
    study : str
        Name of the study it reads.
    read : str or callable
        A key of the study's mapping, or ``read(value) -> float or None``.
    """

    key: str
    study: str
    read: str | Callable

    def value(self, study_value) -> float | None:
        """The computed value from the study's value."""
        raw = study_value[self.read] if isinstance(self.read, str) else self.read(study_value)
        return finite_or_none(raw)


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
        digits), ``'about'`` (within the data file's ``about`` tolerance,
        25 %), ``'bound'`` (computed <= chapter), ``'sign'`` (chapter is
        ``'> 0'``, ``'0'`` or ``'< 0'``), ``'misprint'`` (known misprint,
        see ERRATA) or ``'info'`` (nothing printed).
    note : str
        Why they differ, conventions used.
    skipped : str
        Empty, or why the study behind the row could not run for this vehicle.
    """

    key: str
    quantity: str
    chapter: str
    computed: float | None
    unit: str
    kind: str
    note: str = ""
    skipped: str = ""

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
        return agrees(self.kind, self.chapter, self.computed)

    @property
    def verdict(self) -> str:
        """One of :data:`VERDICTS`."""
        if self.skipped:
            return "skipped"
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
        computed = "-" if self.computed is None else f"{format_number(self.computed)}{unit}"
        rel = self.relative_difference
        rel_text = "-" if rel is None else f"{100 * rel:+.3g} %"
        note = " ".join([f"{self.verdict}."]
                        + ([self.skipped.rstrip(".") + "."] if self.skipped else [])
                        + ([self.note] if self.note else []))
        return [self.quantity, chapter, computed, rel_text, note]

    def to_dict(self) -> dict:
        """JSON-ready row."""
        return {"key": self.key, "quantity": self.quantity, "chapter": self.chapter,
                "computed": finite_or_none(self.computed), "unit": self.unit,
                "kind": self.kind,
                "relative_difference": finite_or_none(self.relative_difference),
                "verdict": self.verdict, "note": self.note, "skipped": self.skipped}


def _delta(i: int) -> Callable:
    return lambda m: m.delta[i]


def _degrees(i: int) -> Callable:
    return lambda m: math.degrees(m.delta[i])


def _final_beta(res, snap: bool = False) -> float:
    """Side slip at the end of a road run [rad]; below 1e-9 rad shown as 0 if ``snap``."""
    beta = float(np.asarray(res.response.outputs["beta"])[-1])
    return 0.0 if snap and abs(beta) < 1e-9 else beta


_ROAD_1 = ("t1", "t2", "theta1", "theta2", "X_O1", "Y_O1", "X_O2", "Y_O2", "alpha0", "beta0")
_ROAD_2 = ("t_end", "X_O", "Y_O", "phi_0", "t_circle_end", "t_line", "X_end")

#: The rows of the reproduction table, in order.
ROWS: tuple[Row, ...] = (
    Row("S_a_25", "steady_state_25", "S_a"),
    Row("S_a_20", "steady_state_20", "S_a"),
    Row("S_y_10", "steady_state_10", "S_y"),
    Row("S_r_10", "steady_state_10", "S_r"),
    Row("C_r_times_vx", "force_coefficients", "C_r"),
    Row("C_beta", "force_coefficients", "C_beta"),
    Row("C_delta", "force_coefficients", "C_delta"),
    Row("D_r_times_vx", "force_coefficients", "D_r"),
    Row("D_beta", "force_coefficients", "D_beta"),
    Row("D_delta", "force_coefficients", "D_delta"),
    Row("inverse_K", "characteristic_numbers", "inverse_K"),
    Row("inverse_K_l", "characteristic_numbers", "inverse_K_l"),
    Row("tangent_speed_squared", "characteristic_numbers", "tangent_speed_squared"),
    Row("tangent_speed", "characteristic_numbers", "tangent_speed"),
    Row("characteristic_speed", "characteristic_numbers", "characteristic_speed"),
    Row("stability_factor", "characteristic_numbers", "K"),
    Row("a_y_max", "maneuver_1_claims", "a_y_hold_end"),
    Row("m1_delta", "maneuver_1", _delta(0)),
    Row("m1_delta_deg", "maneuver_1", _degrees(0)),
    Row("m1_ramp_time", "maneuver_1", lambda m: m.time[1] - m.time[0]),
    Row("m1_v_y0", "maneuver_1_start", "v_y"),
    Row("m1_r0", "maneuver_1_start", "r"),
    Row("m2_delta_1", "maneuver_2", _delta(-1)),
    Row("m2_delta_1_deg", "maneuver_2", _degrees(-1)),
    Row("m2_t_1", "maneuver_2", lambda m: m.time[1]),
    Row("m2_v_y0", "maneuver_2_start", "v_y"),
    Row("m2_r0", "maneuver_2_start", "r"),
    Row("fig_1_19_ramp_time", "scenario_pairs", lambda p: p["fig_1_19"][1].time[1]),
    Row("m1_ay_error_acceleration", "maneuver_1_claims", "a_y_error_acceleration"),
    Row("m1_ay_error_max", "maneuver_1_claims", "a_y_error_max"),
    Row("m1_ay_error_relative", "maneuver_1_claims", "a_y_error_relative"),
    Row("m1_vy_shift", "maneuver_1_claims", "v_y_lag_ls"),
    Row("m1_r_error_time", "maneuver_1_claims", "r_error_t_of_max"),
    Row("m2_vy_lag", "maneuver_2_qss", lambda c: c["v_y"].lag_ls),
    Row("m2_ay_error_max", "maneuver_2_qss", lambda c: c["a_y"].max_abs_error),
    *(Row(f"road1_{k}", "road1_construction", k) for k in _ROAD_1),
    *(Row(f"road2_{k}", "road2_construction", k) for k in _ROAD_2),
    Row("road1_max_error", "road1_path_error", "course"),
    Row("road2_max_error", "road2_at_22", lambda r: r.max_cross_track_error),
    Row("road2_a_c", "road2_construction", lambda c: 22.0**2 / c["R"]),
    Row("road2_max_a_y", "road2_at_22", lambda r: r.max_lateral_acceleration),
    Row("road1_beta_end_10", "road1_at_10", _final_beta),
    Row("road1_beta_end_15", "road1_at_15", lambda r: _final_beta(r, snap=True)),
    Row("road1_beta_end_20", "road1_at_20", _final_beta),
    Row("road1_icr_deviation_least_at_15", "road1_icr_deviation", "least_at_15"),
)


class _Fields(dict):
    def __missing__(self, key):  # the study failed: no number to show
        return "-"


def _note(printed: Printed, study_value=None) -> str:
    fields = _Fields()
    if isinstance(study_value, Mapping):
        fields.update((k, format_number(v) if v is None or isinstance(v, float | int)
                       else str(v)) for k, v in study_value.items())
    return printed.note.format_map(fields)


def table(results: Results, rows: tuple[Row, ...] | None = None) -> list[TableRow]:
    """The reproduction table from the studies of a run.

    Parameters
    ----------
    results : Results
        The run's studies (evaluated as the rows need them).
    rows : tuple of Row, optional
        Default :data:`ROWS`.

    Returns
    -------
    list of TableRow
        In the order of ``rows``; a row whose study failed has
        ``computed=None`` and the reason in ``skipped``.
    """
    printed = chapter_printed()
    other = results.vehicle != Vehicle.from_preset("chapter")
    out = []
    for row in ROWS if rows is None else rows:
        p = printed[row.key]
        reason = results.failure(row.study)
        computed, note = None, _note(p)
        if not reason:
            value = results[row.study]
            computed, note = row.value(value), _note(p, value)
        if other:
            note = f"{note} {_OTHER_CAR}".strip()
        out.append(TableRow(p.key, p.quantity, p.printed, computed, p.unit, p.kind, note,
                            reason))
    return out


def reproduction_table(vehicle: Vehicle | None = None) -> list[TableRow]:
    """The reproduction table alone, as :func:`~lazyveh_ctrl.report.reproduce` writes it.

    Only the studies the rows read run (none of them depends on ``quick``),
    no figure is drawn.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default the chapter's.

    Returns
    -------
    list of TableRow
    """
    vehicle = Vehicle.from_preset("chapter") if vehicle is None else vehicle
    return table(Results(vehicle))
