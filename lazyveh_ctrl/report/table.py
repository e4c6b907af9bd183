"""The tables: the chapter's printed numbers, and the study of another car.

**The reproduction table** (:func:`table`, :func:`reproduction_table`): one
row per printed number, each read from one study.

:data:`ROWS` lists the rows in table order; each names its study (see
:mod:`lazyveh_ctrl.report.studies`) and how to read the computed value from
it: a key of the study's mapping, or a function of its value. The quantity,
the printed value, its unit, the kind of comparison and the note come from
the data file (:func:`~lazyveh_ctrl.report.printed.chapter_printed`); a
note's ``{name}`` fields are filled from the study's mapping. A row whose
study failed is *skipped*, with the reason.

**The study table of a car** (:func:`study_table`, :func:`car_table`), what
:func:`~lazyveh_ctrl.report.reproduce` writes for any car other than the
chapter's: :data:`CAR_ROWS`, the car's handling, gains and lags and what its
maneuvers and road runs give, at the speeds of its own numbers
(:func:`~lazyveh_ctrl.report.studies.car_speeds`). No row is judged against
the chapter; an optional column gives the chapter car's value of the same
row, from the chapter's studies.

Neither table depends on ``quick``: no study they read takes it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping

import numpy as np

from ..core.conventions import STEADY_STATE_NAMES, STEADY_STATE_UNITS, finite_or_none
from ..vehicle import Vehicle
from .printed import Printed, agrees, chapter_printed
from .studies import Results, is_chapter_vehicle

__all__ = ["CAR_HEADER", "CAR_ROWS", "ROWS", "VERDICTS", "CarRow", "Row", "StudyRow",
           "TableRow", "car_table", "format_number", "reproduction_table", "study_table",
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


def _gain(v_x: float, name: str) -> Callable:
    return lambda gains: gains[v_x][name]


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
def _crossing(prediction: str, threshold: float):
    def read(limit):
        return limit.crossing(prediction, threshold, "r").a_y
    return read


def _profile_error(run: str):
    return lambda runs: runs[run].max_cross_track_error


def _delay_margin(label: str):
    def read(loop):  # at the study's margin speed (20 m/s on the chapter's)
        m = loop["margins"][label]
        return float(m.delay_margin[list(m.v_x).index(loop["margin_speed"])])
    return read


#: Beyond the chapter: road 1 along a speed profile, where the car stops being lazy, and
#: the steering loop with a lazy actuator (issue 20).
_BEYOND_ROWS = (
    Row("beyond_profile_static_max_error", "speed_profile_runs", _profile_error("static")),
    Row("beyond_profile_inverse_max_error", "speed_profile_runs", _profile_error("inverse")),
    Row("beyond_profile_inverse_max_a_y", "speed_profile_runs",
        lambda runs: runs["inverse"].max_a_y),
    Row("beyond_profile_constant_max_error", "speed_profile_runs",
        _profile_error("constant")),
    Row("beyond_laziness_r_linear_5", "laziness_limit", _crossing("linear", 0.05)),
    Row("beyond_laziness_r_linear_10", "laziness_limit", _crossing("linear", 0.10)),
    Row("beyond_laziness_r_nonlinear_5", "laziness_limit", _crossing("nonlinear", 0.05)),
    *(Row(f"beyond_loop_{k}", "steering_loop", k) for k in (
        "inverse_ideal", "inverse_ignores", "inverse_compensated", "worn_lqr",
        "worn_lqr_integral", "lane_change_open_loop", "lane_change_lqr",
        "lane_change_lqr_time_on_limit", "lane_change_open_loop_time_on_limit",
        *(f"lane_change_{law}_{fb}{part}" for law in ("static", "preview")
          for fb in ("open_loop", "lqr") for part in ("", "_time_on_limit")))),
    Row("beyond_loop_delay_margin_ideal", "steering_loop", _delay_margin("ideal actuator")),
    Row("beyond_loop_delay_margin_ignores", "steering_loop", "delay_margin_ignores"),
    Row("beyond_loop_delay_margin_knows", "steering_loop", _delay_margin("lazy, LQR knows it")),
    Row("beyond_loop_delay_margin_integral", "steering_loop",
        _delay_margin("lazy, LQR knows it + integral")),
    Row("beyond_above_critical_inverse_lqr", "above_critical", "inverse_lqr"),
    Row("beyond_above_critical_divergence_time", "above_critical",
        "open_loop_divergence_time"),
)


ROWS: tuple[Row, ...] = (
    Row("S_a_25", "steady_state", _gain(25.0, "S_a")),
    Row("S_a_20", "steady_state", _gain(20.0, "S_a")),
    Row("S_y_10", "steady_state", _gain(10.0, "S_y")),
    Row("S_r_10", "steady_state", _gain(10.0, "S_r")),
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
    Row("road2_max_error", "road2_run", lambda r: r.max_cross_track_error),
    Row("road2_a_c", "road2_construction", lambda c: 22.0**2 / c["R"]),
    Row("road2_max_a_y", "road2_run", lambda r: r.max_a_y),
    Row("road1_beta_end_10", "road1_speed_runs", lambda runs: _final_beta(runs[0])),
    Row("road1_beta_end_15", "road1_speed_runs", lambda runs: _final_beta(runs[1], snap=True)),
    Row("road1_beta_end_20", "road1_speed_runs", lambda runs: _final_beta(runs[2])),
    Row("road1_icr_deviation_least_at_15", "road1_icr_deviation", "least_at_tangent"),
    *_BEYOND_ROWS,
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
    other = not is_chapter_vehicle(results.vehicle)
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
    no figure is drawn; those of the chapter's car run once per process
    (shared with the chapter column of :func:`study_table`). They run at the
    chapter's speeds, whatever the car: for another car this judges it
    against the numbers printed for the chapter's (each note says so);
    :func:`car_table` is the study of that
    car that ``reproduce`` writes for it.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default the chapter's.

    Returns
    -------
    list of TableRow
    """
    if vehicle is None or vehicle == Vehicle.from_preset("chapter"):
        return table(_chapter_results())
    return table(Results(vehicle))


_CHAPTER_RESULTS: dict[tuple, Results] = {}


def _chapter_results() -> Results:
    """The chapter car's studies at the chapter's speeds, run once per process.

    Shared by :func:`reproduction_table` and the chapter column of
    :func:`study_table` (pure functions, each evaluated at most once). Kept
    for the current set of :data:`~lazyveh_ctrl.report.studies.STUDIES`
    only: if a study is replaced, the next call runs them anew.
    """
    from . import studies

    key = tuple(studies.STUDIES.items())
    if key not in _CHAPTER_RESULTS:
        _CHAPTER_RESULTS.clear()
        _CHAPTER_RESULTS[key] = Results(Vehicle.from_preset("chapter"),
                                        studies=dict(studies.STUDIES))
    return _CHAPTER_RESULTS[key]


# -- the study table of a car ---------------------------------------------------------
#: Column headers of the study table; ``"chapter car"`` only with the comparison.
CAR_HEADER = ["quantity", "this car", "chapter car", "note"]


@dataclasses.dataclass(frozen=True)
class CarRow:
    """How a row of the study table of a car is computed.

    Attributes
    ----------
    key : str
        Machine name (also in ``numbers.json``).
    quantity : str
        What it is; ``{v}`` is replaced by the row's speed (3 digits).
    unit : str
        SI unit of the value (``""`` for none).
    study : str
        Name of the study it reads.
    read : str or callable
        A key of the study's mapping, or ``read(value)``: a float, a string
        or None.
    speed : callable, optional
        ``speed(speeds) -> float``: the speed of the row [m/s] from the run's
        :class:`~lazyveh_ctrl.report.studies.Speeds`.
    note : str
        How it is computed.
    """

    key: str
    quantity: str
    unit: str
    study: str
    read: str | Callable
    speed: Callable | None = None
    note: str = ""

    def value(self, study_value) -> float | str | None:
        """The value from the study's value (a number is finite or None)."""
        raw = study_value[self.read] if isinstance(self.read, str) else self.read(study_value)
        return raw if isinstance(raw, str) else finite_or_none(raw)


def _show(value, unit: str) -> str:
    if value is None:
        return "-"
    text = value if isinstance(value, str) else format_number(value)
    return f"{text} {unit}" if unit and not isinstance(value, str) else text


@dataclasses.dataclass(frozen=True)
class StudyRow:
    """One row of the study table of a car.

    Attributes
    ----------
    key : str
        Machine name (also the key in ``numbers.json``).
    quantity : str
        What it is, at which speed.
    value : float, str or None
        What the library gives for the car [``unit``]; None if it has none
        (a characteristic speed of an oversteer car).
    unit : str
        SI unit of ``value`` and ``chapter_car``.
    speed : float or None
        The speed of the row [m/s], if it has one.
    note : str
        How it is computed.
    skipped : str
        Empty, or why the study behind the row could not run for this car.
    compared : bool
        Whether the chapter car's value is shown beside it.
    chapter_car : float, str or None
        The same row for the chapter's vehicle (its report's studies), if
        ``compared``.
    chapter_speed : float or None
        The speed of the row for the chapter's vehicle [m/s].
    """

    key: str
    quantity: str
    value: float | str | None
    unit: str
    speed: float | None = None
    note: str = ""
    skipped: str = ""
    compared: bool = False
    chapter_car: float | str | None = None
    chapter_speed: float | None = None

    def header(self) -> list[str]:
        """The column headers of a table of such rows."""
        return CAR_HEADER if self.compared else [h for h in CAR_HEADER if h != "chapter car"]

    def chapter_cell(self) -> str:
        """The chapter car's value as text, with its speed if that differs from the row's."""
        text = _show(self.chapter_car, self.unit)
        if (self.chapter_car is not None and self.chapter_speed is not None
                and self.speed is not None
                and not math.isclose(self.chapter_speed, self.speed, rel_tol=1e-9)):
            text += f" (at {self.chapter_speed:.3g} m/s)"
        return text

    def cells(self) -> list[str]:
        """The table cells as text, in the order of :meth:`header`."""
        note = " ".join(([self.skipped.rstrip(".") + "."] if self.skipped else [])
                        + ([self.note] if self.note else []))
        return [self.quantity, _show(self.value, self.unit),
                *([self.chapter_cell()] if self.compared else []), note]

    def to_dict(self) -> dict:
        """JSON-ready row."""
        out = {"key": self.key, "quantity": self.quantity,
               "value": self.value if isinstance(self.value, str) else
               finite_or_none(self.value), "unit": self.unit,
               "speed": finite_or_none(self.speed), "note": self.note, "skipped": self.skipped}
        if self.compared:
            out["chapter_car"] = (self.chapter_car if isinstance(self.chapter_car, str) else
                                  finite_or_none(self.chapter_car))
            out["chapter_speed"] = finite_or_none(self.chapter_speed)
        return out


def _speed_row(i: int) -> Callable:
    return lambda s: s.steady_state[i]


def _nth(i: int) -> Callable:
    return lambda by_speed: list(by_speed.values())[i]


_GAIN_NAMES = dict(zip(STEADY_STATE_NAMES, ("v_y", "r", "beta", "a_y", "kappa"), strict=True))
_LAG_NOTE = ("-G'(0)/G(0) of delta -> the signal: under a slow steer ramp the transient "
             "follows the QSS response this much later.")


def _steady_rows() -> list[CarRow]:
    rows = []
    for i, role in ((0, "start of maneuver 1"), (2, "maneuver 2 and road 1"),
                    (3, "top of maneuver 1")):
        for name in STEADY_STATE_NAMES:
            unit = STEADY_STATE_UNITS[name]
            rows.append(CarRow(f"{name}_{i}", f"{name} at v_x = {{v}} m/s ({role})",
                               "" if unit == "1" else unit, "steady_state",
                               lambda g, i=i, name=name: _nth(i)(g)[name], _speed_row(i),
                               f"Steady-state response delta -> {_GAIN_NAMES[name]}, G(0) "
                               "of the lateral plant (eqs. 1.21-1.24, 1.40)." if i == 0
                               else ""))
        for out in ("v_y", "r", "a_y"):
            rows.append(CarRow(f"lag_{out}_{i}", f"lag time of {out} at v_x = {{v}} m/s "
                               f"({role})", "s", "lags",
                               lambda g, i=i, out=out: _nth(i)(g)[out], _speed_row(i),
                               _LAG_NOTE if i == 0 and out == "v_y" else ""))
    return rows


def _run_beta(i: int) -> Callable:
    return lambda runs: _final_beta(runs[i], snap=True)


#: The rows of the study table of a car, in order.
CAR_ROWS: tuple[CarRow, ...] = (
    CarRow("steer_behaviour", "steer behaviour (the sign of K)", "", "characteristic_numbers",
           "steer_behaviour"),
    CarRow("stability_factor", "understeer gradient K, eq. (1.31)", "s^2/m^2",
           "characteristic_numbers", "K"),
    CarRow("characteristic_speed", "characteristic speed sqrt(1/K)", "m/s",
           "characteristic_numbers", "characteristic_speed",
           note="Only an understeer car has one."),
    CarRow("critical_speed", "critical speed v_c, eq. (1.30)", "m/s", "characteristic_numbers",
           "critical_speed",
           note="sqrt(-1/K), where a pole of the lateral plant crosses zero (the pole "
                "locus gives the same speed). Only an oversteer car has one."),
    CarRow("tangent_speed", "tangent speed v_t (S_beta = 0, Sect. 1.3.2)", "m/s",
           "characteristic_numbers", "tangent_speed",
           note="Below it the side slip is positive, above it negative; none if it is not "
                "below the critical speed."),
    CarRow("speed_scale", "factor on the chapter's maneuver and road speeds", "", "speeds",
           lambda s: s.scale, note="1 unless the car's critical speed asks for less."),
    CarRow("highest_speed", "highest speed of any run", "m/s", "speeds",
           lambda s: s.all()[-1]),
    *_steady_rows(),
    CarRow("m1_delta", "steer of maneuver 1, a_y,max / S_a at its top speed {v} m/s "
           "(eq. 1.71)", "rad", "maneuver_1", _delta(0), lambda s: s.maneuver_1[1]),
    CarRow("m1_a_y_hold_end", "a_y at the end of the hold at {v} m/s, maneuver 1", "m/s^2",
           "maneuver_1_claims", "a_y_hold_end", lambda s: s.maneuver_1[1],
           "The transient; its steady state is the chapter's a_y,max = 4.91 m/s^2."),
    CarRow("m1_ay_error_max", "max |a_y - a_y,QSS| in maneuver 1", "m/s^2",
           "maneuver_1_claims", "a_y_error_max", lambda s: s.maneuver_1[1],
           "Transient by the fast engine from the steady state at t = 0; QSS = "
           "S(v_x(t)) delta."),
    CarRow("m1_ay_error_relative", "max |a_y - a_y,QSS| / max |a_y,QSS|, maneuver 1", "",
           "maneuver_1_claims", "a_y_error_relative", lambda s: s.maneuver_1[1]),
    CarRow("m1_vy_lag", "v_y lag behind the QSS response in maneuver 1", "s",
           "maneuver_1_claims", "v_y_lag_ls", lambda s: s.maneuver_1[1],
           "Least-squares time shift (compare_qss lag_ls)."),
    CarRow("m2_delta_1", "final steer delta_1 of maneuver 2 at {v} m/s, a_y,max / S_a "
           "(eq. 1.74)", "rad", "maneuver_2", _delta(-1), lambda s: s.maneuver_2),
    CarRow("m2_t_1", "ramp time t_1 of maneuver 2 at 1 deg/s (eq. 1.75)", "s", "maneuver_2",
           lambda m: m.time[1], lambda s: s.maneuver_2),
    CarRow("m2_vy_lag", "v_y lag behind the QSS response in maneuver 2", "s", "maneuver_2_qss",
           lambda c: c["v_y"].lag_ls, lambda s: s.maneuver_2,
           "Least-squares time shift (compare_qss lag_ls)."),
    CarRow("m2_ay_error_max", "max |a_y - a_y,QSS| in maneuver 2", "m/s^2", "maneuver_2_qss",
           lambda c: c["a_y"].max_abs_error, lambda s: s.maneuver_2),
    CarRow("road1_max_error", "max cross-track error, road 1 at {v} m/s, static law "
           "(Fig. 1.24)", "m", "road1_path_error", "course", lambda s: s.road1,
           "Static law delta = kappa(v_x t)/S_kappa(v_x); distance of the mass centre from "
           "the nearest road point."),
    CarRow("road2_max_error", "max cross-track error, road 2 at {v} m/s, static law "
           "(Fig. 1.25)", "m", "road2_run", lambda r: r.max_cross_track_error,
           lambda s: s.road2),
    CarRow("road2_max_a_y", "max |a_y| on road 2 at {v} m/s", "m/s^2", "road2_run",
           lambda r: r.max_a_y, lambda s: s.road2),
    *(CarRow(f"road1_beta_end_{i}", "side slip at the end of road 1 at {v} m/s (Fig. 1.27)",
             "rad", "road1_speed_runs", _run_beta(i), lambda s, i=i: s.road1_effect[i],
             "On the R2 = 80 m arc, in steady state." if i == 0 else "")
      for i in range(3)),
    *(CarRow(f"road1_icr_deviation_{i}", "|global ICR - road centre| at the end of road 1 "
             "at {v} m/s (Fig. 1.27)", "m", "road1_icr_deviation",
             lambda d, i=i: d["deviations"][i], lambda s, i=i: s.road1_effect[i])
      for i in range(3)),
    *(CarRow(f"mismatch_{law}", f"max cross-track error, road 2 at {{v}} m/s, mismatched "
             f"plant, {law}", "m", "feedback_mismatch",
             lambda fm, k=k: fm["runs"][k].max_cross_track_error, lambda s: s.mismatch,
             "The plant has C_a1 20 % high and C_a2 20 % low." if k == 0 else "")
      for k, law in ((0, "static law"), (1, "static law + LQR"))),
    CarRow("beyond_profile_static_max_error", "max cross-track error, road 1 along the "
           "limit speed profile (a_y 4 m/s^2, a_x in [-3, 2] m/s^2), static law", "m",
           "speed_profile_runs", _profile_error("static"),
           note="v_max 30 m/s, or 95 % of an oversteer car's critical speed."),
    CarRow("beyond_profile_inverse_max_error", "the same, inverse law", "m",
           "speed_profile_runs", _profile_error("inverse")),
    CarRow("beyond_laziness_r_linear_10", "a_y where the linear S-gains' QSS yaw rate "
           "misses by 10 % (Fiala, mu 0.9)", "m/s^2", "laziness_limit",
           _crossing("linear", 0.10), note="'-' if never within 0.95 of the limit."),
    CarRow("beyond_laziness_r_nonlinear_5", "a_y where the nonlinear steady state's QSS yaw "
           "rate misses by 5 % (Fiala, mu 0.9)", "m/s^2", "laziness_limit",
           _crossing("nonlinear", 0.05)),
)


def _car_values(results: Results, rows: tuple[CarRow, ...]) -> dict[str, tuple]:
    """``{key: (value, speed, skipped)}`` of each row for a run's studies."""
    speeds = None if results.failure("speeds") else results["speeds"]
    out = {}
    for row in rows:
        speed = None if row.speed is None or speeds is None else float(row.speed(speeds))
        reason = results.failure(row.study)
        out[row.key] = (None if reason else row.value(results[row.study]), speed, reason)
    return out


def _chapter_car_values() -> dict[str, tuple]:
    """The study-table values of the chapter's car at the chapter's speeds (one run)."""
    return _car_values(_chapter_results(), CAR_ROWS)


def study_table(results: Results, compare_chapter: bool = False,
                rows: tuple[CarRow, ...] | None = None) -> list[StudyRow]:
    """The study table of a car from the studies of a run.

    Parameters
    ----------
    results : Results
        The run's studies, usually on the ``'car'`` basis.
    compare_chapter : bool
        Add the chapter car's value of each row (its studies at the
        chapter's speeds run once per process, about a second).
    rows : tuple of CarRow, optional
        Default :data:`CAR_ROWS`.

    Returns
    -------
    list of StudyRow
        In the order of ``rows``; a row whose study failed has ``value=None``
        and the reason in ``skipped``.
    """
    rows = CAR_ROWS if rows is None else rows
    chapter = _chapter_car_values() if compare_chapter else {}
    out = []
    for row, (value, speed, reason) in zip(rows, _car_values(results, rows).values(),
                                           strict=True):
        ch_value, ch_speed, _ = chapter.get(row.key, (None, None, ""))
        quantity = row.quantity.format(v="-" if speed is None else f"{speed:.3g}")
        out.append(StudyRow(row.key, quantity, value, row.unit, speed, row.note, reason,
                            bool(compare_chapter), ch_value, ch_speed))
    return out


def car_table(vehicle: Vehicle, compare_chapter: bool = False) -> list[StudyRow]:
    """The study table of a car alone, as :func:`~lazyveh_ctrl.report.reproduce` writes it.

    Only the studies the rows read run, at the speeds of the car's own
    numbers (the ``'car'`` basis); no figure is drawn.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    compare_chapter : bool
        Add the chapter car's value of each row.

    Returns
    -------
    list of StudyRow

    Examples
    --------
    >>> rows = {r.key: r for r in car_table(Vehicle.from_preset("oversteer-demo"))}
    >>> rows["steer_behaviour"].value, round(rows["critical_speed"].value, 3)
    ('oversteer', 27.386)
    >>> rows["road1_beta_end_1"].quantity  # Fig. 1.27 at its own tangent speed
    'side slip at the end of road 1 at 10 m/s (Fig. 1.27)'
    """
    return study_table(Results(vehicle, basis="car"), compare_chapter)
