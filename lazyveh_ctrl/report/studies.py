"""The studies of the report: pure functions with declared inputs, memoised per run.

A :class:`Study` names a function and its inputs: ``vehicle``, ``quick`` or
other studies, by name (the function's parameters). :data:`STUDIES` holds
them all, in an order where every input comes before the studies that use
it. :class:`Results` evaluates them for one vehicle and one ``quick``, each at
most once. A study that raises one of the library's bad-input errors
(:class:`~lazyveh_ctrl.errors.LazyVehError`, e.g. a maneuver above the
critical speed) *fails*; every study that needs it is then skipped with the
same reason, and so are the table rows and figures that read them. Any other
exception is a bug and propagates. Warnings raised by a study are kept in
its log.

Only studies with a ``quick`` input depend on it (map grids, Monte Carlo
samples); the table's studies do not.
"""

from __future__ import annotations

import dataclasses
import inspect
import warnings
from collections.abc import Callable, Iterable
from functools import partial

import numpy as np

from ..core.conventions import PATH_STATES, STEADY_STATE_NAMES
from ..errors import LazyVehError
from ..vehicle import Vehicle

__all__ = ["BASE_INPUTS", "MC_DT", "MC_SEED", "MC_SPREAD", "STUDIES", "Results", "Study",
           "monte_carlo_samples", "speed_top"]

#: Inputs every run provides: the car and the ``quick`` flag.
BASE_INPUTS = ("vehicle", "quick")
#: Seed of the Monte Carlo study.
MC_SEED = 20240501
#: Output step of the Monte Carlo runs [s]: the road projection of every sample
#: dominates the cost, and at 0.05 s the max errors agree with 0.01 s to 4 digits.
MC_DT = 0.05
#: Relative half-widths of the Monte Carlo spread.
MC_SPREAD = {"mass": 0.1, "yaw_inertia": 0.1, "cornering_stiffness_front": 0.15,
             "cornering_stiffness_rear": 0.15}
_MISMATCH = {"cornering_stiffness_front": 1.2, "cornering_stiffness_rear": 0.8}


@dataclasses.dataclass(frozen=True)
class Study:
    """A pure function of the car, ``quick`` and other studies.

    Attributes
    ----------
    name : str
        Name, also the parameter name under which other studies, rows and
        figures receive its value.
    func : callable
        Called with the values of its inputs, in order.
    inputs : tuple of str
        Names among :data:`BASE_INPUTS` and the names of other studies.
    label : str
        What it is, for the log and skip reasons (``'maneuver 1'``).
    """

    name: str
    func: Callable
    inputs: tuple[str, ...]
    label: str


#: Every study of the report, by name, inputs first.
STUDIES: dict[str, Study] = {}


def _register(name: str, label: str, func: Callable, inputs: Iterable[str]) -> None:
    inputs = tuple(inputs)
    for i in inputs:
        if i not in BASE_INPUTS and i not in STUDIES:
            raise RuntimeError(f"study {name!r}: input {i!r} is not a study defined before it")
    STUDIES[name] = Study(name, func, inputs, label)


def _study(label: str):
    """Register a function as a study; its parameters are its inputs."""
    def deco(func):
        _register(func.__name__, label, func, inspect.signature(func).parameters)
        return func
    return deco


class Results:
    """The studies of one run, evaluated on demand, each at most once.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    quick : bool
        Coarse grids and few Monte Carlo samples for the studies that take it.
    studies : dict of str to Study, optional
        Default :data:`STUDIES`.
    """

    def __init__(self, vehicle: Vehicle, quick: bool = False,
                 studies: dict[str, Study] | None = None):
        self.vehicle, self.quick = vehicle, bool(quick)
        self.studies = STUDIES if studies is None else studies
        self._values: dict = {"vehicle": vehicle, "quick": self.quick}
        self._failures: dict[str, str] = {}
        self._logs: dict[str, list[str]] = {}

    def evaluate(self, name: str) -> None:
        """Run a study (and its inputs) unless it has run.

        Parameters
        ----------
        name : str
            A name of :attr:`studies` (or of :data:`BASE_INPUTS`).
        """
        if name in self._values or name in self._failures:
            return
        study = self.studies[name]
        for i in study.inputs:
            self.evaluate(i)
        reason = self.failure(study.inputs)
        if reason:
            self._failures[name] = reason
            return
        log = self._logs.setdefault(name, [])
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                value = study.func(*(self._values[i] for i in study.inputs))
            except LazyVehError as exc:
                self._failures[name] = f"{study.label}: {exc}"
                log.append(self._failures[name])
            else:
                self._values[name] = value
        log.extend(f"{study.label}: warning: {w.message}" for w in caught)

    def failure(self, names: str | Iterable[str]) -> str:
        """Why a study (or the first of several) cannot give a value; ``''`` if it can.

        Parameters
        ----------
        names : str or iterable of str
            Study names; each is evaluated first.

        Returns
        -------
        str
            The reason of the first failing study it depends on, e.g.
            ``'scenario pairs: ...'``, or ``''``.
        """
        for name in [names] if isinstance(names, str) else names:
            self.evaluate(name)
            if name in self._failures:
                return self._failures[name]
        return ""

    def __getitem__(self, name: str):
        """The value of a study; ``KeyError`` naming the reason if it failed."""
        reason = self.failure(name)
        if reason:
            raise KeyError(f"study {name!r} has no value: {reason}")
        return self._values[name]

    def log(self) -> list[str]:
        """Failures and warnings of the studies that ran, in the order of :attr:`studies`."""
        return [line for name in self.studies for line in self._logs.get(name, [])]


def speed_top(handling, top: float) -> float:
    """``top`` [m/s], or 95 % of the critical speed if that is lower."""
    v_c = handling.critical_speed
    return top if v_c is None else min(top, 0.95 * v_c)


def monte_carlo_samples(quick: bool) -> int:
    """Number of Monte Carlo plants: 16 when ``quick``, else 100."""
    return 16 if quick else 100


# -- steady state and handling -------------------------------------------------
@_study("handling")
def handling(vehicle):
    """:func:`lazyveh_ctrl.plant.handling` of the car."""
    from ..plant import handling

    return handling(vehicle)


def _steady_state(vehicle, v_x):
    from ..plant import steady_state_gains

    gains = np.asarray(steady_state_gains(vehicle, v_x), dtype=float)
    return dict(zip(STEADY_STATE_NAMES, gains.tolist(), strict=True))


for _v in (10.0, 15.0, 20.0, 25.0):
    _register(f"steady_state_{_v:g}", f"steady state at {_v:g} m/s",
              partial(_steady_state, v_x=_v), ("vehicle",))


@_study("characteristic numbers")
def characteristic_numbers(vehicle, handling):
    """K, 1/K, 1/(K l), the tangent speed and its square (eqs. 1.31, 1.62-1.66)."""
    k, v_t = handling.stability_factor, handling.tangent_speed
    return {"K": k, "inverse_K": 1.0 / k if k else None,
            "inverse_K_l": 1.0 / (k * vehicle.wheelbase) if k else None,
            "tangent_speed": v_t, "tangent_speed_squared": None if v_t is None else v_t**2,
            "characteristic_speed": handling.characteristic_speed}


@_study("force-system coefficients")
def force_coefficients(vehicle):
    """Coefficients of eqs. (1.7)-(1.8) at v_x = 1 m/s (C_r, D_r scale with 1/v_x)."""
    from ..core.model import force_coefficients

    return {k: float(np.asarray(c)) for k, c in force_coefficients(vehicle.params, 1.0).items()}


# -- the chapter maneuvers ---------------------------------------------------------
@_study("maneuver 1")
def maneuver_1(vehicle):
    """Maneuver 1, :func:`lazyveh_ctrl.maneuvers.chapter_speed_ramp`."""
    from ..maneuvers import chapter_speed_ramp

    return chapter_speed_ramp(vehicle)


@_study("maneuver 2")
def maneuver_2(vehicle):
    """Maneuver 2, :func:`lazyveh_ctrl.maneuvers.chapter_steer_ramp`."""
    from ..maneuvers import chapter_steer_ramp

    return chapter_steer_ramp(vehicle)


@_study("maneuver 1 initial state")
def maneuver_1_start(vehicle, maneuver_1):
    """Initial state of maneuver 1 by name (eqs. 1.72-1.73)."""
    return dict(zip(PATH_STATES, maneuver_1.initial_state(vehicle).tolist(), strict=True))


@_study("maneuver 2 initial state")
def maneuver_2_start(vehicle, maneuver_2):
    """Initial state of maneuver 2 by name (eqs. 1.76-1.77)."""
    return dict(zip(PATH_STATES, maneuver_2.initial_state(vehicle).tolist(), strict=True))


@_study("maneuver 1 QSS comparison")
def maneuver_1_qss(vehicle, maneuver_1):
    """Transient against QSS in maneuver 1 (:func:`lazyveh_ctrl.compare_qss`)."""
    from ..laziness import compare_qss

    return compare_qss(vehicle, maneuver_1)


@_study("maneuver 2 QSS comparison")
def maneuver_2_qss(vehicle, maneuver_2):
    """Transient against QSS in maneuver 2."""
    from ..laziness import compare_qss

    return compare_qss(vehicle, maneuver_2)


@_study("maneuver 1 claims")
def maneuver_1_claims(maneuver_1, maneuver_1_qss):
    """The numbers behind the chapter's claims on maneuver 1 (Figs. 1.6-1.8).

    The a_y the maneuver reaches at the end of its 25 m/s hold, the largest
    |a_y error| while accelerating and over the whole run, its time, the
    relative error, the v_y lags and the time of the largest r error.
    """
    cmp, m = maneuver_1_qss, maneuver_1
    t = np.asarray(cmp.transient.time, dtype=float)
    a_y = np.asarray(cmp.transient.outputs["a_y"], dtype=float)
    err = np.abs(cmp["a_y"].error)
    t_hold_end = float(m.time[2])
    return {"t_hold_end": t_hold_end, "a_y_hold_end": float(np.interp(t_hold_end, t, a_y)),
            "a_y_transient_max": float(np.nanmax(np.abs(a_y))),
            "a_y_error_acceleration": float(np.nanmax(err[t <= m.time[1] + 1e-9])),
            "a_y_error_max": float(np.nanmax(err)),
            "a_y_error_t_of_max": cmp["a_y"].t_of_max,
            "a_y_error_relative": cmp["a_y"].max_rel_error,
            "v_y_lag_ls": cmp["v_y"].lag_ls, "v_y_lag_analytic": cmp["v_y"].lag_analytic,
            "r_error_t_of_max": cmp["r"].t_of_max}


@_study("scenario pairs")
def scenario_pairs(vehicle):
    """The scenario pairs of Figs. 1.16 and 1.19-1.22."""
    from ..maneuvers import scenario_pairs

    return scenario_pairs(vehicle)


@_study("scenario pair responses")
def pair_responses(vehicle, scenario_pairs):
    """The transient response of every scenario-pair maneuver, by pair."""
    from ..simulation import simulate

    return {name: [simulate(vehicle, m) for m in ms] for name, ms in scenario_pairs.items()}


@_study("scenario pairs QSS comparison")
def scenario_pairs_qss(vehicle, scenario_pairs, pair_responses):
    """QSS comparison summaries of the pairs of Figs. 1.19-1.22, by maneuver description."""
    from ..laziness import compare_qss

    return {name: {m.description: compare_qss(vehicle, m, r).summary()
                   for m, r in zip(scenario_pairs[name], pair_responses[name], strict=True)}
            for name in ("fig_1_19", "fig_1_20", "fig_1_21", "fig_1_22")}


@_study("merge maneuver")
def merge(vehicle):
    """The merge of Fig. 1.16, :func:`lazyveh_ctrl.maneuvers.chapter_merge`."""
    from ..maneuvers import chapter_merge

    return chapter_merge(vehicle)


@_study("merge response")
def merge_response(vehicle, merge):
    """Transient response of the merge."""
    from ..simulation import simulate

    return simulate(vehicle, merge)


@_study("merge QSS comparison")
def merge_qss(vehicle, merge, merge_response):
    """Transient against QSS in the merge."""
    from ..laziness import compare_qss

    return compare_qss(vehicle, merge, merge_response)


# -- maps ----------------------------------------------------------------------------
@_study("steady-state surface map")
def surface_map(vehicle, quick, handling):
    """Steady-state map over v_x x delta (Figs. 1.13-1.16): 11 x 11 quick, else 31 x 31."""
    from ..maps import steady_state_map

    n = 11 if quick else 31
    top = speed_top(handling, 30.0)
    return steady_state_map(vehicle, np.linspace(min(5.0, 0.5 * top), top, n),
                            np.radians(np.linspace(0.0, 3.0, n)))


@_study("ICR map")
def icr_map(vehicle, quick, handling):
    """Body-frame ICR map (Figs. 1.17, 1.19-1.22)."""
    from ..maps import icr_map

    top = speed_top(handling, 30.0)
    return icr_map(vehicle, np.arange(5.0, top + 1e-9, 5.0 if quick else 2.5),
                   np.radians(np.linspace(0.5, 3.0, 6 if quick else 11)))


def _laziness_map(vehicle, quick, kind):
    from ..laziness import laziness_map

    kw = {}
    if quick:
        kw = ({"magnitudes": np.radians([1.0, 2.0]), "rates": np.radians([1.0, 4.0])}
              if kind == "steer" else {"magnitudes": [10.0, 20.0], "rates": [4.0, 15.0]})
    return laziness_map(vehicle, kind, **kw)


for _kind in ("steer", "speed"):
    _register(f"laziness_map_{_kind}", f"laziness map of {_kind} ramps",
              partial(_laziness_map, kind=_kind), ("vehicle", "quick"))


# -- roads and path following -------------------------------------------------------
@_study("road 1 construction")
def road1_construction():
    """:func:`lazyveh_ctrl.roads.chapter_construction` of road 1."""
    from ..roads import chapter_construction

    return chapter_construction(1)


@_study("road 2 construction")
def road2_construction():
    """:func:`lazyveh_ctrl.roads.chapter_construction` of road 2."""
    from ..roads import chapter_construction

    return chapter_construction(2)


@_study("road 1")
def road1():
    """The chapter's road 1."""
    from ..roads import chapter_road_1

    return chapter_road_1()


@_study("road 2")
def road2():
    """The chapter's road 2."""
    from ..roads import chapter_road_2

    return chapter_road_2()


def _follow(vehicle, road, v_x, **kw):
    from ..follow import follow_road

    return follow_road(vehicle, road, v_x, check=False, **kw)


for _road, _v in (("road1", 10.0), ("road1", 15.0), ("road1", 20.0), ("road2", 22.0)):
    _register(f"{_road}_at_{_v:g}", f"road {_road[-1]} at {_v:g} m/s (static law)",
              partial(_follow, v_x=_v), ("vehicle", _road))
_register("road1_at_20_body", "road 1 at 20 m/s (static law, initial_heading='body')",
          partial(_follow, v_x=20.0, initial_heading="body"), ("vehicle", "road1"))


@_study("road 1 path error")
def road1_path_error(road1_at_20, road1_at_20_body):
    """Max cross-track error on road 1 at 20 m/s for both initial-heading conventions."""
    return {"course": road1_at_20.max_cross_track_error,
            "body": road1_at_20_body.max_cross_track_error}


def _icr_deviation_end(res) -> float | None:
    """Distance of the global ICR from the road's centre of curvature at the end [m]."""
    x0, y0 = (np.asarray(a, dtype=float) for a in res.icr_path)
    xc, yc = (np.asarray(a, dtype=float) for a in res.road_centers)
    d = np.hypot(x0 - xc, y0 - yc)
    finite = np.isfinite(d)
    return float(d[finite][-1]) if finite.any() else None


@_study("road 1 ICR deviation")
def road1_icr_deviation(road1_at_10, road1_at_15, road1_at_20):
    """ICR deviation from the road centre at the end of road 1, at 10, 15 and 20 m/s.

    ``least_at_15`` is deviation(15) - min(deviation(10), deviation(20)) [m].
    """
    dev = {v: _icr_deviation_end(r) for v, r in ((10, road1_at_10), (15, road1_at_15),
                                                 (20, road1_at_20))}
    least = None if None in dev.values() else dev[15] - min(dev[10], dev[20])
    return {**{f"deviation_{v}": d for v, d in dev.items()}, "least_at_15": least}


@_study("feed-forward laws")
def feedforward_laws(vehicle, road1, road2, road1_at_20, road2_at_22):
    """Static, preview and inverse laws on road 1 at 20 m/s and road 2 at 22 m/s."""
    return {road.name: {"static": static, **{law: _follow(vehicle, road, v_x, law=law)
                                             for law in ("preview", "inverse")}}
            for road, v_x, static in ((road1, 20.0, road1_at_20), (road2, 22.0, road2_at_22))}


@_study("LQR schedule")
def lqr_design(vehicle):
    """:func:`lazyveh_ctrl.steering.lqr_schedule` of the car."""
    from ..steering import lqr_schedule

    return lqr_schedule(vehicle)


@_study("feedback under mismatch")
def feedback_mismatch(vehicle, road2, lqr_design):
    """Road 2 at 22 m/s on a plant with C_a1 20 % high and C_a2 20 % low.

    Static and inverse feed-forward, each alone and with the scheduled LQR.
    """
    plant = vehicle.replace(**{f: w * getattr(vehicle, f) for f, w in _MISMATCH.items()},
                            name=f"{vehicle.name or 'vehicle'} mismatched")
    runs = [_follow(vehicle, road2, 22.0, law=law, feedback=fb, plant=plant,
                    design=lqr_design if fb else None)
            for law in ("static", "inverse") for fb in (None, "lqr")]
    return {"plant": plant, "runs": runs}


@_study("Monte Carlo")
def monte_carlo(vehicle, quick, road2, lqr_design):
    """Seeded Monte Carlo on road 2 at 22 m/s: max cross-track error per plant [m].

    :data:`MC_SPREAD` around the car, :func:`monte_carlo_samples` plants,
    static law alone and with the LQR, via :func:`lazyveh_ctrl.robustness.sweep`.
    """
    from ..robustness import sweep

    n = monte_carlo_samples(quick)
    out = {}
    for fb in (None, "lqr"):
        kw = {"road": road2, "v_x": 22.0, "law": "static", "feedback": fb, "check": False,
              "dt": MC_DT}
        if fb:
            kw["design"] = lqr_design
        out["static" + (" + lqr" if fb else "")] = sweep(
            "follow", vehicle, spread=MC_SPREAD, n=n, seed=MC_SEED,
            **kw).column("max_cross_track_error")
    return out


del _v, _kind, _road
