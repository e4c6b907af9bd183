"""What ``numbers.json`` holds: the table and every study, by name, in SI units.

:data:`SECTIONS` lists its parts; each names the studies it reads, where it
goes in the file and how the values are written. ``numbers.json`` is made
from the studies alone, so it is the same whichever figures are drawn (or
none); a section whose study failed is ``null`` and the reason is in
``log``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ..core.conventions import SIGNAL_UNITS, STEADY_STATE_UNITS, finite_or_none
from ..plant import critical_speed_on_locus
from .studies import MC_DT, MC_SEED, MC_SPREAD, Results, monte_carlo_samples
from .table import StudyRow, TableRow

__all__ = ["SECTIONS", "Section", "jsonable", "numbers"]

_UNITS = "SI (m, s, rad, kg, N) unless a field says otherwise"


@dataclasses.dataclass(frozen=True)
class Section:
    """A part of ``numbers.json``.

    Attributes
    ----------
    path : tuple of str
        Where it goes (``("studies", "handling")``).
    inputs : tuple of str
        The studies it reads (or ``'quick'``).
    write : callable
        ``write(*values)``: the JSON-ready content from the input values.
    """

    path: tuple[str, ...]
    inputs: tuple[str, ...]
    write: Callable


def _handling(h) -> dict:
    return {"stability_factor": h.stability_factor, "steer_behaviour": h.steer_behaviour,
            "characteristic_speed": h.characteristic_speed,
            "critical_speed": h.critical_speed,
            "critical_speed_on_locus": critical_speed_on_locus(h.vehicle),
            "tangent_speed": h.tangent_speed,
            "units": {"stability_factor": "s^2/m^2", "speeds": "m/s"}}


def _maneuver(m, start) -> dict:
    return {"time": m.time, "v_x": m.v_x, "delta": m.delta, "initial_state": start}


def _laziness_map(lm) -> dict:
    steer = lm.kind == "steer"
    return {"magnitudes": lm.magnitudes, "rates": lm.rates, "output": lm.output,
            "max_error": lm.max_error, "deviation_time": lm.deviation_time,
            "threshold": lm.threshold, "claims": lm.claims,
            "units": {"magnitudes": SIGNAL_UNITS["delta" if steer else "v_x"],
                      "rates": "rad/s" if steer else "m/s^2",
                      "max_error": SIGNAL_UNITS[lm.output], "deviation_time": "s"}}


def _monte_carlo(quick, errors, speeds) -> dict:
    return {"n": monte_carlo_samples(quick), "seed": MC_SEED,
            "method": "lazyveh_ctrl.robustness.sweep", "unit": "m", "dt": MC_DT,
            "spread": MC_SPREAD, "v_x": speeds.monte_carlo,
            **{k: {"mean": float(np.mean(e)), "p95": float(np.percentile(e, 95)),
                   "max": float(np.max(e)), "samples": e} for k, e in errors.items()}}


def _speed_profile(runs) -> dict:
    prof = runs["profile"]
    return {"profile": prof.to_dict(), "limits": runs["limits"],
            "mean_speed": runs["mean_speed"],
            **{k: runs[k].to_dict() for k in ("static", "inverse", "constant")},
            "units": {"limits": "m/s^2 (a_y_max, a_x_min, a_x_max), m/s (v_x_max)",
                      "mean_speed": "m/s", "profile": "s [m], v_x [m/s]"}}


def _steering_loop(loop) -> dict:
    # the units once, by kind (a "v_x" key holds speeds only, wherever it is in the file)
    margins = {label: {k: v for k, v in m.to_dict().items() if k != "units"}
               for label, m in loop["margins"].items()}
    return {**{k: v for k, v in loop.items() if k != "margins"}, "margins": margins,
            "units": {"speeds": "m/s (v_x, worn_v_x, lane_change_v_x, margin_speed and the "
                                "margins' v_x)",
                      "lane_change_rate_limit": "rad/s", "lane_change_lqr_max_delta_cmd": "rad",
                      "lane_change_*_time_on_limit": "- (fraction of the run)",
                      "cross-track errors": "m (inverse_*, worn_lqr*, the other "
                                            "lane_change_*)",
                      "margins": "gain_margin -, phase_margin deg, gain_crossover rad/s, "
                                 "delay_margin s, T_d s",
                      "delay_margin_ignores": "s"}}


def _by_speed(values: dict) -> dict:
    """A mapping keyed by speed [m/s] with the speeds as JSON keys (``'10'``)."""
    return {f"{v:g}": x for v, x in values.items()}


def _to_dict(result) -> dict:
    return result.to_dict()


def _summary(result) -> dict:
    return result.summary


def _same(value):
    return value


#: The parts of ``numbers.json`` after ``vehicle``, ``quick``, ``units`` and
#: ``table``, in order (``log`` closes the file).
SECTIONS: tuple[Section, ...] = (
    Section(("studies", "handling"), ("handling",), _handling),
    Section(("studies", "speeds"), ("speeds",), lambda s: s.to_dict()),
    Section(("studies", "steady_state_gains"), ("steady_state",), _by_speed),
    Section(("studies", "steady_state_gains_units"), (),
            lambda: {**STEADY_STATE_UNITS, "keys": "v_x [m/s]"}),
    Section(("studies", "lag_times"), ("lags",),
            lambda lags: {**_by_speed(lags), "units": "s", "keys": "v_x [m/s]"}),
    Section(("studies", "force_coefficients_at_1_m_per_s"), ("force_coefficients",), _same),
    Section(("studies", "road1_construction"), ("road1_construction",), _same),
    Section(("studies", "road2_construction"), ("road2_construction",), _same),
    Section(("studies", "maneuver_1"), ("maneuver_1", "maneuver_1_start"), _maneuver),
    Section(("studies", "maneuver_2"), ("maneuver_2", "maneuver_2_start"), _maneuver),
    Section(("studies", "maneuver_1_qss"), ("maneuver_1_qss",), _summary),
    Section(("studies", "maneuver_2_qss"), ("maneuver_2_qss",), _summary),
    Section(("studies", "follow1"), ("road1_run",), _to_dict),
    Section(("studies", "follow1_body"), ("road1_run_body",), _to_dict),
    Section(("studies", "follow2"), ("road2_run",), _to_dict),
    Section(("studies", "speed_effect_road1"), ("road1_speed_runs",),
            lambda runs: {f"{r.v_x:g}": r.to_dict() for r in runs}),
    Section(("merge_qss",), ("merge_qss",), _summary),
    Section(("scenario_pairs_qss",), ("scenario_pairs_qss",), _same),
    *(Section(("laziness_maps", kind), (f"laziness_map_{kind}",), _laziness_map)
      for kind in ("steer", "speed")),
    Section(("feedforward_laws",), ("feedforward_laws",),
            lambda laws: {road: {law: r.to_dict() for law, r in runs.items()}
                          for road, runs in laws.items()}),
    Section(("feedback_mismatch",), ("feedback_mismatch",),
            lambda fm: {"plant": fm["plant"].to_dict(),
                        "runs": [r.to_dict() for r in fm["runs"]]}),
    Section(("monte_carlo",), ("quick", "monte_carlo", "speeds"), _monte_carlo),
    Section(("speed_profile_road1",), ("speed_profile_runs",), _speed_profile),
    Section(("laziness_limit",), ("laziness_limit",), _to_dict),
    Section(("laziness_maps", "steer_fiala"), ("laziness_map_fiala",), _laziness_map),
    Section(("steering_loop",), ("steering_loop",), _steering_loop),
    Section(("above_critical",), ("above_critical",),
            lambda a: None if a is None else {
                **a, "units": {"speeds": "m/s (critical_speed, v_x)", "inverse_lqr": "m",
                               "open_loop_divergence_time": "s"}}),
    Section(("standard_tests",), ("standard_tests",),
            lambda sheet: [res.to_dict() for res in sheet]),
)


def jsonable(obj):
    """``obj`` with numpy arrays and scalars as JSON types; inf and nan become None.

    Parameters
    ----------
    obj : object
        Nested dicts, lists, tuples, arrays and scalars.

    Returns
    -------
    object
        The same structure, with string keys, lists and finite floats or None.
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return finite_or_none(obj)
    return obj


def numbers(results: Results, rows: list[TableRow] | list[StudyRow],
            sections: tuple[Section, ...] | None = None) -> dict:
    """Everything ``numbers.json`` holds, JSON-ready.

    Parameters
    ----------
    results : Results
        The run's studies; every study a section reads is evaluated.
    rows : list of TableRow or of StudyRow
        The table of the same run: the reproduction table (``'chapter'``
        basis) or the study table of the car (``'car'`` basis).
    sections : tuple of Section, optional
        Default :data:`SECTIONS`.

    Returns
    -------
    dict
        ``vehicle``, ``quick``, ``basis``, ``units``, ``table``, the
        sections, and ``log`` (failures and warnings of the studies).
    """
    out: dict = {"vehicle": results.vehicle.to_dict(), "quick": results.quick,
                 "basis": results.basis, "units": _UNITS, "table": [r.to_dict() for r in rows]}
    for section in SECTIONS if sections is None else sections:
        *parents, leaf = section.path
        node = out
        for p in parents:
            node = node.setdefault(p, {})
        failed = results.failure(section.inputs)
        node[leaf] = None if failed else section.write(*(results[i] for i in section.inputs))
    out["log"] = results.log()
    return jsonable(out)
