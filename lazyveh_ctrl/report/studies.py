"""The studies of the report: pure functions with declared inputs, memoised per run.

A :class:`Study` names a function and its inputs: ``vehicle``, ``quick``,
``basis`` or other studies, by name (the function's parameters). :data:`STUDIES` holds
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

Every speed a study runs at comes from one study, ``speeds`` (a
:class:`Speeds`), by role: the start and top of maneuver 1, the road 1 run
of Figs. 1.24 and 1.26, the Fig. 1.27 runs and so on. On the ``'chapter'``
basis they are the chapter's (:func:`chapter_speeds`), whatever the car: the
reproduction judges the car against the printed numbers at the printed
speeds. On the ``'car'`` basis (a study of another car) they are the ones
the car's own numbers call for (:func:`car_speeds`): the Fig. 1.27 runs
around its own tangent speed, and every run of an oversteer car below 95 %
of its critical speed (and of that of every varied plant it drives).
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
import warnings
from collections.abc import Callable, Iterable
from functools import partial

import numpy as np

from ..core.conventions import OUTPUTS, PATH_STATES, STEADY_STATE_NAMES, finite_or_none
from ..errors import LazyVehError, check_option
from ..plant import CRITICAL_FRACTION
from ..speed_profile import LONGITUDINAL_LIMITS
from ..vehicle import Vehicle

__all__ = ["BASES", "BASE_INPUTS", "CHAPTER_TOP_SPEED", "MC_DT",
           "MC_SEED", "MC_SPREAD", "MISMATCH", "STUDIES", "TANGENT_RATIOS", "Results", "Speeds",
           "Study", "car_speeds", "chapter_speeds", "is_chapter_vehicle", "mismatched_plant",
           "monte_carlo_samples", "speed_top"]

#: Inputs every run provides: the car, the ``quick`` flag and the speed basis.
BASE_INPUTS = ("vehicle", "quick", "basis")
#: The speed bases of a run: the chapter's speeds, or those of the car itself.
BASES = ("chapter", "car")
#: Seed of the Monte Carlo study.
MC_SEED = 20240501
#: Output step of the Monte Carlo runs [s]: the road projection of every sample
#: dominates the cost, and at 0.05 s the max errors agree with 0.01 s to 4 digits.
MC_DT = 0.05
#: Relative half-widths of the Monte Carlo spread.
MC_SPREAD = {"mass": 0.1, "yaw_inertia": 0.1, "cornering_stiffness_front": 0.15,
             "cornering_stiffness_rear": 0.15}
#: Factors of the mismatched plant of the feedback study.
MISMATCH = {"cornering_stiffness_front": 1.2, "cornering_stiffness_rear": 0.8}
#: The chapter's highest speed [m/s]: the merge, Fig. 1.19 and the maps run to it.
CHAPTER_TOP_SPEED = 30.0
#: Speeds of the Fig. 1.27 runs over the tangent speed: the chapter's 10, 15 and
#: 20 m/s about its v_t = 15 m/s (below, at and above it, Sect. 1.3.4).
TANGENT_RATIOS = (2.0 / 3.0, 1.0, 4.0 / 3.0)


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
    basis : {'chapter', 'car'}
        The speeds of the studies (see the module docstring): the chapter's
        (default), or those the car's own numbers call for.

    Raises
    ------
    OptionError
        If ``basis`` is not one of :data:`BASES`.
    """

    def __init__(self, vehicle: Vehicle, quick: bool = False,
                 studies: dict[str, Study] | None = None, basis: str = "chapter"):
        check_option("basis", basis, BASES)
        self.vehicle, self.quick, self.basis = vehicle, bool(quick), basis
        self.studies = STUDIES if studies is None else studies
        self._values: dict = {"vehicle": vehicle, "quick": self.quick, "basis": basis}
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
    """``top`` [m/s], or :data:`CRITICAL_FRACTION` (95 %) of the critical speed if lower."""
    v_c = handling.critical_speed
    return min(top, CRITICAL_FRACTION * v_c)


def monte_carlo_samples(quick: bool) -> int:
    """Number of Monte Carlo plants: 16 when ``quick``, else 100."""
    return 16 if quick else 100


def is_chapter_vehicle(vehicle: Vehicle) -> bool:
    """Whether a car is the chapter's: its parameters and tire law, whatever its name.

    Parameters
    ----------
    vehicle : Vehicle

    Returns
    -------
    bool
        True for ``Vehicle.from_preset("chapter")`` and any car with the same
        six parameters and tire (a renamed copy of its TOML file).
    """
    chapter = Vehicle.from_preset("chapter")
    return bool(np.array_equal(vehicle.params, chapter.params)) and vehicle.tire == chapter.tire


@dataclasses.dataclass(frozen=True)
class Speeds:
    """The forward speeds of a run, by role [m/s].

    Attributes
    ----------
    basis : str
        ``'chapter'`` (:func:`chapter_speeds`) or ``'car'`` (:func:`car_speeds`).
    scale : float
        Factor on the chapter's speeds [-]: 1, unless an oversteer car's
        critical speed asks for less.
    steady_state : tuple of float
        Steady-state gains and lags (the chapter: 10, 15, 20, 25).
    maneuver_1 : tuple of (float, float)
        Start and top of maneuver 1, and of the speed ramps of Figs. 1.16,
        1.20 and of the speed laziness map (the chapter: 10, 25).
    maneuver_2 : float
        Maneuver 2, the steer ramps of Figs. 1.16, 1.21, 1.22 and of the
        steer laziness map (the chapter: 20).
    top : float
        The highest ramp end: the second ramp of Fig. 1.19 and the merge of
        Fig. 1.16 (the chapter: 30).
    road1 : float
        Road 1 in Figs. 1.24, 1.26 and the feed-forward laws (the chapter:
        20, maneuver 2's speed, Sect. 1.3.4).
    road1_effect : tuple of float
        Road 1 in Fig. 1.27, below, at and above the tangent speed (the
        chapter: 10, 15, 20).
    road2 : float
        Road 2 in Fig. 1.25 and the feed-forward laws (the chapter: 22, for
        a_c = 4.84 m/s^2 on the 100 m arc).
    mismatch : float
        Road 2 in the feedback-under-mismatch study.
    monte_carlo : float
        Road 2 in the Monte Carlo study.
    notes : tuple of str
        Why these speeds, in sentences for the report.
    """

    basis: str
    scale: float
    steady_state: tuple[float, ...]
    maneuver_1: tuple[float, float]
    maneuver_2: float
    top: float
    road1: float
    road1_effect: tuple[float, ...]
    road2: float
    mismatch: float
    monte_carlo: float
    notes: tuple[str, ...] = ()

    def all(self) -> tuple[float, ...]:
        """Every speed of the run, sorted, each once [m/s]."""
        return tuple(sorted({*self.steady_state, *self.maneuver_1, self.maneuver_2, self.top,
                             self.road1, *self.road1_effect, self.road2, self.mismatch,
                             self.monte_carlo}))

    def to_dict(self) -> dict:
        """JSON-ready, with the unit."""
        return {**dataclasses.asdict(self), "unit": "m/s"}


def chapter_speeds() -> Speeds:
    """The chapter's speeds (Sects. 1.3.1-1.3.4), for the reproduction.

    Returns
    -------
    Speeds
        Basis ``'chapter'``, scale 1.
    """
    return Speeds("chapter", 1.0, steady_state=(10.0, 15.0, 20.0, 25.0),
                  maneuver_1=(10.0, 25.0), maneuver_2=20.0, top=CHAPTER_TOP_SPEED,
                  road1=20.0, road1_effect=(10.0, 15.0, 20.0), road2=22.0, mismatch=22.0,
                  monte_carlo=22.0, notes=("The chapter's speeds (Sects. 1.3.1-1.3.4).",))


def _lowest_critical_speed(params) -> float:
    """The lowest critical speed of a set of cars [m/s] (inf if none has one)."""
    from ..plant import critical_speeds

    return float(np.min(critical_speeds(params)))


def _scaled_params(vehicle: Vehicle, factors: dict[str, float]) -> np.ndarray:
    """The car's parameters with some multiplied by ``factors`` (by field name).

    Plain parameters, not a vehicle: for a car at the edge of
    :data:`~lazyveh_ctrl.vehicle.PARAMETER_RANGES` they may lie outside it,
    which only the study that drives such a plant refuses (the others run).
    """
    from ..core.conventions import PARAM_NAMES

    return np.array([p * factors.get(name, 1.0)
                     for name, p in zip(PARAM_NAMES, vehicle.params, strict=True)])


def _spread_corners(vehicle: Vehicle) -> np.ndarray:
    """Parameters of every corner of the Monte Carlo box (K is monotone in each)."""
    from itertools import product

    fields = list(MC_SPREAD)
    return np.array([_scaled_params(vehicle, {f: 1 + s * MC_SPREAD[f]
                                              for f, s in zip(fields, signs, strict=True)})
                     for signs in product((-1.0, 1.0), repeat=len(fields))])


def mismatched_plant(vehicle: Vehicle) -> Vehicle:
    """The plant of the feedback study: :data:`MISMATCH` applied to the car."""
    return vehicle.replace(**{f: w * getattr(vehicle, f) for f, w in MISMATCH.items()},
                           name=f"{vehicle.name or 'vehicle'} mismatched")


def car_speeds(vehicle: Vehicle, handling) -> Speeds:
    r"""The speeds the car's own numbers call for: a study of that car.

    * An understeer or neutral car has no critical speed: the chapter's
      speeds (the maneuvers' steers still come from the car's own
      :math:`S_a`, eqs. 1.71 and 1.74).
    * An oversteer car runs below :data:`CRITICAL_FRACTION` of its critical
      speed :math:`v_c`: the chapter's speeds are scaled by
      :math:`\min(1, 0.95\,v_c / 30)`, so that its highest, 30 m/s, stays
      below :math:`0.95\,v_c`.
    * Fig. 1.27 runs road 1 at :data:`TANGENT_RATIOS` times the car's
      tangent speed :math:`v_t` (the chapter's 10, 15, 20 m/s about its
      15 m/s), the highest capped at :math:`0.95\,v_c`; with no tangent
      speed below :math:`v_c`, at a third, two thirds and all of the top
      speed.
    * The feedback and Monte Carlo studies drive other plants (the
      mismatched one, the corners of the spread): road 2 below 95 % of
      their critical speeds too.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    handling : Handling
        Its :func:`lazyveh_ctrl.plant.handling`.

    Returns
    -------
    Speeds
        Basis ``'car'``, with the reasons in ``notes``.
    """
    ch = chapter_speeds()
    name = vehicle.name or "the car"
    v_c = handling.critical_speed
    limit = CRITICAL_FRACTION * v_c
    top = speed_top(handling, ch.top)
    f = top / ch.top

    def scaled(v):
        return tuple(f * x for x in v) if isinstance(v, tuple) else f * v

    k = handling.stability_factor + 0.0  # no "-0" in the notes
    if not math.isfinite(v_c):
        verb = "understeers" if handling.steer_behaviour == "understeer" else "is neutral"
        notes = [f"{name} {verb} (K = {k:.4g} s^2/m^2"
                 + (f", characteristic speed {handling.characteristic_speed:.4g} m/s"
                    if handling.characteristic_speed else "")
                 + "): it has no critical speed, so the maneuvers and roads run at the "
                 "chapter's speeds, with steer angles from its own S_a (eqs. 1.71, 1.74)."]
    elif f < 1.0:
        notes = [f"{name} oversteers (K = {k:.4g} s^2/m^2): its critical speed is v_c = "
                 f"{v_c:.4g} m/s. Every run stays below {100 * CRITICAL_FRACTION:g} % of v_c: "
                 f"the chapter's speeds are scaled by {f:.4g}, so that its highest, "
                 f"{ch.top:g} m/s, becomes {top:.4g} m/s; the maneuvers' steer angles come "
                 "from its own S_a (eqs. 1.71, 1.74)."]
    else:
        notes = [f"{name} oversteers (K = {k:.4g} s^2/m^2): its critical speed is v_c = "
                 f"{v_c:.4g} m/s. The chapter's speeds, up to {ch.top:g} m/s, all stay below "
                 f"{100 * CRITICAL_FRACTION:g} % of v_c and are kept; the maneuvers' steer "
                 "angles come from its own S_a (eqs. 1.71, 1.74)."]
    v_t = handling.tangent_speed
    if v_t is not None and v_t < limit:
        effect = tuple(dict.fromkeys(min(r * v_t, limit) for r in TANGENT_RATIOS))
        notes.append("Fig. 1.27 runs road 1 at " + _listed(effect) + " m/s: "
                     + _listed(TANGENT_RATIOS, fractions=True)
                     + f" times its tangent speed v_t = {v_t:.4g} m/s (the chapter: 10, 15 "
                     "and 20 m/s about its v_t = 15 m/s)"
                     + (f", the highest capped at {100 * CRITICAL_FRACTION:g} % of v_c"
                        if TANGENT_RATIOS[-1] * v_t > limit else "") + ".")
    else:
        effect = tuple(top * i / 3 for i in (1, 2, 3))
        notes.append("It has no tangent speed below its critical speed (S_beta does not "
                     "change sign): Fig. 1.27 runs road 1 at " + _listed(effect) + " m/s, a "
                     "third, two thirds and all of the top speed.")
    road2 = scaled(ch.road2)
    mismatch = min(road2, CRITICAL_FRACTION * _lowest_critical_speed(
        _scaled_params(vehicle, MISMATCH)))
    monte_carlo = min(road2, CRITICAL_FRACTION * _lowest_critical_speed(
        _spread_corners(vehicle)))
    for what, v in (("the mismatched plant of the feedback study (C_a1 +20 %, C_a2 -20 %)",
                     mismatch), ("a plant of the Monte Carlo spread", monte_carlo)):
        if v < road2:
            notes.append(f"{what[0].upper()}{what[1:]} has a lower critical speed: that study "
                         f"runs road 2 at {v:.4g} m/s, {100 * CRITICAL_FRACTION:g} % of it.")
    return Speeds("car", f, steady_state=scaled(ch.steady_state),
                  maneuver_1=scaled(ch.maneuver_1), maneuver_2=scaled(ch.maneuver_2), top=top,
                  road1=scaled(ch.road1), road1_effect=effect, road2=road2, mismatch=mismatch,
                  monte_carlo=monte_carlo, notes=tuple(notes))


def _listed(values, fractions: bool = False) -> str:
    """``'10, 15 and 20'``: numbers in words, 4 digits (or as fractions: ``'2/3, 1 and 4/3'``)."""
    from fractions import Fraction

    text = [str(Fraction(v).limit_denominator(12)) if fractions else f"{v:.4g}"
            for v in values]
    return text[0] if len(text) == 1 else ", ".join(text[:-1]) + " and " + text[-1]


# -- steady state and handling -------------------------------------------------
@_study("handling")
def handling(vehicle):
    """:func:`lazyveh_ctrl.plant.handling` of the car."""
    from ..plant import handling

    return handling(vehicle)


@_study("speeds")
def speeds(vehicle, basis, handling):
    """The run's :class:`Speeds`: :func:`chapter_speeds` or :func:`car_speeds`."""
    return chapter_speeds() if basis == "chapter" else car_speeds(vehicle, handling)


@_study("steady state")
def steady_state(vehicle, speeds):
    """Steady-state gains by name at each speed of ``speeds.steady_state``, by speed."""
    from ..plant import steady_state_gains

    gains = np.asarray(steady_state_gains(vehicle, list(speeds.steady_state)), dtype=float)
    return {v: dict(zip(STEADY_STATE_NAMES, g.tolist(), strict=True))
            for v, g in zip(speeds.steady_state, gains, strict=True)}


@_study("lag times")
def lags(vehicle, speeds):
    """Lag times -G'(0)/G(0) [s] by output at each speed of ``speeds.steady_state``."""
    from ..plant import lag_times

    tau = np.asarray(lag_times(vehicle, list(speeds.steady_state)), dtype=float)
    return {v: dict(zip(OUTPUTS, t.tolist(), strict=True))
            for v, t in zip(speeds.steady_state, tau, strict=True)}


@_study("characteristic numbers")
def characteristic_numbers(vehicle, handling):
    """K, 1/K, 1/(K l), the tangent speed and its square (eqs. 1.31, 1.62-1.66)."""
    k, v_t = handling.stability_factor, handling.tangent_speed
    return {"K": k, "inverse_K": 1.0 / k if k else None,
            "inverse_K_l": 1.0 / (k * vehicle.wheelbase) if k else None,
            "tangent_speed": v_t, "tangent_speed_squared": None if v_t is None else v_t**2,
            "characteristic_speed": handling.characteristic_speed,
            "critical_speed": finite_or_none(handling.critical_speed),
            "steer_behaviour": handling.steer_behaviour}


@_study("force-system coefficients")
def force_coefficients(vehicle):
    """Coefficients of eqs. (1.7)-(1.8) at v_x = 1 m/s (C_r, D_r scale with 1/v_x)."""
    from ..core.model import force_coefficients

    return {k: float(np.asarray(c)) for k, c in force_coefficients(vehicle.params, 1.0).items()}


# -- the chapter maneuvers ---------------------------------------------------------
def _steer_for(vehicle, v_x: float) -> float:
    """The steer that gives the chapter's a_y,max in steady state at ``v_x`` [rad]."""
    from ..maneuvers import CHAPTER_A_Y_MAX
    from ..plant import steady_state_gains

    return CHAPTER_A_Y_MAX / float(steady_state_gains(vehicle, v_x, output="a_y"))


@_study("maneuver 1")
def maneuver_1(vehicle, speeds):
    """Maneuver 1, :func:`lazyveh_ctrl.maneuvers.chapter_speed_ramp`, at ``speeds.maneuver_1``.

    At other speeds than the chapter's the same recipe: up at a_x,max, held
    2 s, down at the same rate, held 2 s, delta from eq. (1.71) at the top.
    """
    from ..maneuvers import A_X_MAX, Maneuver, chapter_speed_ramp

    if speeds.scale == 1.0:
        return chapter_speed_ramp(vehicle)
    v0, v1 = speeds.maneuver_1
    ramp = (v1 - v0) / A_X_MAX
    m = Maneuver([0.0, ramp, ramp + 2.0, 2 * ramp + 2.0, 2 * ramp + 4.0],
                 [v0, v1, v1, v0, v0], [_steer_for(vehicle, v1)] * 5,
                 name="chapter-speed-ramp",
                 description=f"Maneuver 1: v_x {v0:.3g} -> {v1:.3g} -> {v0:.3g} m/s at a_x = "
                             f"{A_X_MAX:g} m/s^2, delta from eq. (1.71)")
    m.check(vehicle)
    return m


@_study("maneuver 2")
def maneuver_2(vehicle, speeds):
    """Maneuver 2, :func:`lazyveh_ctrl.maneuvers.chapter_steer_ramp`, at ``speeds.maneuver_2``."""
    from ..maneuvers import chapter_steer_ramp

    m = chapter_steer_ramp(vehicle, v_x=speeds.maneuver_2)
    if speeds.scale == 1.0:
        return m
    return dataclasses.replace(m, description="Maneuver 2: delta 0 -> delta_1 (eq. 1.74) at "
                                              f"1 deg/s at {speeds.maneuver_2:.3g} m/s")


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

    The a_y the maneuver reaches at the end of its hold at the top speed,
    the largest |a_y error| while accelerating and over the whole run, its
    time, the relative error, the v_y lags and the time of the largest r
    error.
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


def _scaled_pairs(vehicle, speeds, settle: float) -> dict:
    """:func:`lazyveh_ctrl.maneuvers.scenario_pairs` at the run's speeds.

    The ramp times of the chapter are kept, except where it ties them to
    a_x,max (the two ramps of Fig. 1.19): there the rate is kept.
    """
    from ..maneuvers import A_X_MAX, speed_ramp, steer_ramp

    (v0, v1), vs, vt = speeds.maneuver_1, speeds.maneuver_2, speeds.top
    one, two, three = (math.radians(x) for x in (1.0, 2.0, 3.0))
    d_m1, d_m2 = _steer_for(vehicle, v1), _steer_for(vehicle, vs)

    def sr(v_end, t, d):
        return speed_ramp(vehicle, v0, v_end, t, d, settle,
                          f"{v0:.3g}->{v_end:.3g} m/s in {t:.3g} s")

    def st(d0, d1, t, label):
        return steer_ramp(vehicle, vs, d0, d1, t, settle, label)

    return {
        "fig_1_16_speed": (sr(v1, 2.0, d_m1), sr(v1, 4.0, d_m1)),
        "fig_1_16_steer": (st(0.0, d_m2, 1.0, "0->delta_1 in 1 s"),
                           st(0.0, d_m2, 2.0, "0->delta_1 in 2 s")),
        "fig_1_19": (sr(v1, (v1 - v0) / A_X_MAX, two), sr(vt, (vt - v0) / A_X_MAX, two)),
        "fig_1_20": (sr(v1, 2.0, two), sr(v1, 1.0, two)),
        "fig_1_21": (st(one, two, 1.0, "1->2 deg in 1 s"), st(one, three, 2.0, "1->3 deg in 2 s")),
        "fig_1_22": (st(one, two, 1.0, "1->2 deg in 1 s"), st(one, two, 0.5, "1->2 deg in 0.5 s")),
    }


@_study("scenario pairs")
def scenario_pairs(vehicle, speeds):
    """The scenario pairs of Figs. 1.16 and 1.19-1.22 at the run's speeds."""
    from ..maneuvers import scenario_pairs

    if speeds.scale == 1.0:
        return scenario_pairs(vehicle)
    return _scaled_pairs(vehicle, speeds, settle=3.0)


@_study("scenario pair responses")
def pair_responses(vehicle, scenario_pairs):
    """The transient response of every scenario-pair maneuver, by pair."""
    from ..simulation import simulate

    return {name: [simulate(vehicle, m) for m in ms] for name, ms in scenario_pairs.items()}


@_study("scenario pairs QSS comparison")
def scenario_pairs_qss(vehicle, scenario_pairs, pair_responses):
    """QSS comparison summaries of the pairs of Figs. 1.19-1.22, by maneuver description."""
    from ..laziness import compare_qss

    return {name: {m.description: compare_qss(vehicle, m, r).summary
                   for m, r in zip(scenario_pairs[name], pair_responses[name], strict=True)}
            for name in ("fig_1_19", "fig_1_20", "fig_1_21", "fig_1_22")}


@_study("merge maneuver")
def merge(vehicle, speeds):
    """The merge of Fig. 1.16, :func:`lazyveh_ctrl.maneuvers.chapter_merge`, at the run's speeds.

    delta 3 -> 0 deg while v_x rises from the start of maneuver 1 to the top
    speed in 3 s, then held 2 s.
    """
    from ..maneuvers import Maneuver, chapter_merge

    if speeds.scale == 1.0:
        return chapter_merge(vehicle)
    v0, vt = speeds.maneuver_1[0], speeds.top
    m = Maneuver([0.0, 3.0, 5.0], [v0, vt, vt], [math.radians(3.0), 0.0, 0.0],
                 name="chapter-merge", description=f"Fig. 1.16: delta 3 -> 0 deg while v_x "
                                                   f"{v0:.3g} -> {vt:.3g} m/s in 3 s")
    m.check(vehicle)
    return m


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
    top = speed_top(handling, CHAPTER_TOP_SPEED)
    return steady_state_map(vehicle, np.linspace(min(5.0, 0.5 * top), top, n),
                            np.radians(np.linspace(0.0, 3.0, n)))


@_study("ICR map")
def icr_map(vehicle, quick, handling):
    """Body-frame ICR map (Figs. 1.17, 1.19-1.22)."""
    from ..maps import icr_map

    top = speed_top(handling, CHAPTER_TOP_SPEED)
    # from 5 m/s in steps of 5 (2.5); an oversteer car with a top below 5 m/s: half and all of it
    v_x = np.arange(5.0, top + 1e-9, 5.0 if quick else 2.5) if top >= 5.0 else [0.5 * top, top]
    return icr_map(vehicle, v_x, np.radians(np.linspace(0.5, 3.0, 6 if quick else 11)))


# The speed ramps of the laziness map, from the start of maneuver 1 (10 m/s in the
# chapter): laziness_map's own default, and the quick run's, over the chapter's speeds.
_SPEED_RAMPS = np.array([3.75, 7.5, 11.25, 15.0])
_SPEED_RAMPS_QUICK = np.array([10.0, 20.0])


def _laziness_map(vehicle, quick, speeds, kind):
    from ..laziness import laziness_map

    kw = {}
    if quick:
        kw = ({"magnitudes": np.radians([1.0, 2.0]), "rates": np.radians([1.0, 4.0])}
              if kind == "steer" else {"magnitudes": _SPEED_RAMPS_QUICK, "rates": [4.0, 15.0]})
    if speeds.scale != 1.0:  # the chapter's operating points, scaled
        kw["v_x" if kind == "steer" else "v_x_start"] = (speeds.maneuver_2 if kind == "steer"
                                                       else speeds.maneuver_1[0])
        if kind == "speed":
            kw["magnitudes"] = speeds.scale * (_SPEED_RAMPS_QUICK if quick else _SPEED_RAMPS)
    return laziness_map(vehicle, kind, **kw)


for _kind in ("steer", "speed"):
    _register(f"laziness_map_{_kind}", f"laziness map of {_kind} ramps",
              partial(_laziness_map, kind=_kind), ("vehicle", "quick", "speeds"))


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


@_study("road 1 run")
def road1_run(vehicle, road1, speeds):
    """Road 1 at ``speeds.road1`` with the static law (Figs. 1.24, 1.26)."""
    return _follow(vehicle, road1, speeds.road1)


@_study("road 1 run, initial_heading='body'")
def road1_run_body(vehicle, road1, speeds):
    """Road 1 at ``speeds.road1``, starting with the body axis on the road tangent."""
    return _follow(vehicle, road1, speeds.road1, initial_heading="body")


@_study("road 1 speed runs")
def road1_speed_runs(vehicle, road1, speeds, road1_run):
    """Road 1 at each of ``speeds.road1_effect`` (Fig. 1.27); the road 1 run is reused."""
    return tuple(road1_run if v == speeds.road1 else _follow(vehicle, road1, v)
                 for v in speeds.road1_effect)


@_study("road 2 run")
def road2_run(vehicle, road2, speeds):
    """Road 2 at ``speeds.road2`` with the static law (Fig. 1.25)."""
    return _follow(vehicle, road2, speeds.road2)


@_study("road 1 path error")
def road1_path_error(road1_run, road1_run_body):
    """Max cross-track error of the road 1 run for both initial-heading conventions."""
    return {"course": road1_run.max_cross_track_error,
            "body": road1_run_body.max_cross_track_error}


def _icr_deviation_end(res) -> float | None:
    """Distance of the global ICR from the road's centre of curvature at the end [m]."""
    x0, y0 = (np.asarray(a, dtype=float) for a in res.icr_path)
    xc, yc = (np.asarray(a, dtype=float) for a in res.road_centers)
    d = np.hypot(x0 - xc, y0 - yc)
    finite = np.isfinite(d)
    return float(d[finite][-1]) if finite.any() else None


@_study("road 1 ICR deviation")
def road1_icr_deviation(road1_speed_runs):
    """ICR deviation from the road centre at the end of road 1, for each Fig. 1.27 run.

    ``deviations`` in the order of the runs, ``deviation_<v>`` by speed, and
    ``least_at_tangent``: deviation(middle run) - min(deviation(first),
    deviation(last)) [m] (the middle run is at the tangent speed).
    """
    speeds_ = [r.v_x for r in road1_speed_runs]
    dev = [_icr_deviation_end(r) for r in road1_speed_runs]
    least = (None if None in dev or len(dev) != 3 else dev[1] - min(dev[0], dev[2]))
    return {"speeds": speeds_, "deviations": dev,
            **{f"deviation_{v:g}": d for v, d in zip(speeds_, dev, strict=True)},
            "least_at_tangent": least}


@_study("feed-forward laws")
def feedforward_laws(vehicle, road1, road2, road1_run, road2_run):
    """Static, preview and inverse laws on the road 1 and road 2 runs' roads and speeds."""
    return {run.road.name: {"static": run, **{law: _follow(vehicle, run.road, run.v_x, law=law)
                                              for law in ("preview", "inverse")}}
            for run in (road1_run, road2_run)}


@_study("LQR schedule")
def lqr_design(vehicle):
    """:func:`lazyveh_ctrl.steering.lqr_schedule` of the car."""
    from ..steering import lqr_schedule

    return lqr_schedule(vehicle)


@_study("feedback under mismatch")
def feedback_mismatch(vehicle, road2, lqr_design, speeds):
    """Road 2 at ``speeds.mismatch`` on a plant with C_a1 20 % high and C_a2 20 % low.

    Static and inverse feed-forward, each alone and with the scheduled LQR.
    """
    plant = mismatched_plant(vehicle)
    runs = [_follow(vehicle, road2, speeds.mismatch, law=law, feedback=fb, plant=plant,
                    design=lqr_design if fb else None)
            for law in ("static", "inverse") for fb in (None, "lqr")]
    return {"plant": plant, "runs": runs}


@_study("Monte Carlo")
def monte_carlo(vehicle, quick, road2, lqr_design, speeds):
    """Seeded Monte Carlo on road 2 at ``speeds.monte_carlo``: max cross-track error per plant [m].

    :data:`MC_SPREAD` around the car, :func:`monte_carlo_samples` plants,
    static law alone and with the LQR, via :func:`lazyveh_ctrl.robustness.sweep`.
    """
    from ..robustness import sweep

    n = monte_carlo_samples(quick)
    out = {}
    for fb in (None, "lqr"):
        kw = {"road": road2, "v_x": speeds.monte_carlo, "law": "static", "feedback": fb,
              "check": False, "dt": MC_DT}
        if fb:
            kw["design"] = lqr_design
        out["static" + (" + lqr" if fb else "")] = sweep(
            "follow", vehicle, spread=MC_SPREAD, n=n, seed=MC_SEED,
            **kw).column("max_cross_track_error")
    return out


#: The ``limit`` speed profile of the beyond-chapter road 1 study: a_y_max [m/s^2],
#: a_x_min, a_x_max [m/s^2], v_x_max [m/s] (capped below an oversteer car's critical speed).
PROFILE_LIMITS = {"a_y_max": 4.0, **LONGITUDINAL_LIMITS}
#: The saturating tire of the beyond-chapter laziness limit: Fiala, friction 0.9.
LAZINESS_TIRE_MU = 0.9


@_study("road 1 along the limit speed profile")
def speed_profile_runs(vehicle, road1, handling):
    """Road 1 along the ``limit`` profile of :data:`PROFILE_LIMITS`, and at its mean speed.

    The static and inverse laws along the profile; the static law at the
    profile's mean speed (road length over its duration), the constant-speed
    run of the same duration.
    """
    from .. import speed_profile

    limits = dict(PROFILE_LIMITS)
    v_c = handling.critical_speed
    if math.isfinite(v_c):
        limits["v_x_max"] = min(limits["v_x_max"], CRITICAL_FRACTION * v_c)
    prof = speed_profile.limit(vehicle, road1, **limits)
    mean = road1.length / float(prof.time(road1.length))
    runs = {law: _follow(vehicle, road1, prof, law=law) for law in ("static", "inverse")}
    return {"profile": prof, "limits": limits, "mean_speed": mean, **runs,
            "constant": _follow(vehicle, road1, mean)}


@_study("laziness map of steer ramps on a Fiala tire")
def laziness_map_fiala(vehicle, quick, speeds):
    """The steer-ramp laziness map of the car on the Fiala tire (mu :data:`LAZINESS_TIRE_MU`).

    The ramps run on the nonlinear plant; the QSS is still the linear S-gains.
    """
    from ..tires import Tire

    fiala = dataclasses.replace(vehicle, tire=Tire("fiala", mu=LAZINESS_TIRE_MU))
    return _laziness_map(fiala, quick, speeds, "steer")


#: Most steps the laziness limit's explicit solver may need for the report to run it
#: (about 1000 take 2 CPU-s): a stiffer car's laziness limit is skipped with the reason.
LAZINESS_LIMIT_MAX_STEPS = 5000
# DOP853 (laziness_limit's solver) is stable for decay rates up to about 6 / step.
_DOP853_STABLE = 6.0


def _check_not_stiff(vehicle) -> None:
    """Refuse a car whose laziness limit would take the explicit solver too many steps.

    The steps are at least the ramp's duration times the fastest decay rate
    over DOP853's stability bound; the decay rates of eq. (1.14) are bounded
    by :math:`|A_{11}| + |A_{22}|` at the ramp's speed (the bound the fast
    engine sizes its steps by, ``core.integrate.MAX_STIFF_STEP``). A tiny,
    very stiff car would otherwise run for many minutes.
    """
    from ..core.model import base_coefficients
    from ..errors import ManeuverError
    from ..maneuvers import chapter_steer_ramp

    try:
        ramp = chapter_steer_ramp(vehicle)  # the maneuver laziness_limit scales
    except LazyVehError:
        return  # laziness_limit says why
    v_x = float(np.min(ramp.v_x))
    m, iz, (c_beta, _, _, d_r, _, _) = base_coefficients(vehicle.params[None, :])
    rate = float(np.max(-c_beta / m - d_r / iz)) / v_x
    duration = float(ramp.time[-1] - ramp.time[0])
    steps = duration * rate / _DOP853_STABLE
    if steps > LAZINESS_LIMIT_MAX_STEPS:
        raise ManeuverError(
            f"the car is too stiff for the laziness limit in the report: its yaw and "
            f"side-slip modes decay at up to {rate:.3g} 1/s at {v_x:g} m/s, so the explicit "
            f"solver would take about {steps:.3g} steps over the {duration:.3g} s steer "
            f"ramp (the report runs at most {LAZINESS_LIMIT_MAX_STEPS})")


@_study("standard tests")
def standard_tests(vehicle, basis):
    """The car's test sheet: the standard tests at their defaults, for a study of a car.

    Every test of :mod:`lazyveh_ctrl.proving_ground`
    (:func:`~lazyveh_ctrl.proving_ground.run_test`); none for the chapter's
    reproduction (``'chapter'`` basis), which the chapter's numbers judge. A test
    that needs a dimension the car lacks (ISO 3888-2: width, overhangs) is left out.

    A test the car cannot run (no steady state) is a result that says so, not a failure
    of the study. About 0.3 CPU-s on the linear tire (no figure).
    """
    if basis == "chapter":
        return ()
    from ..proving_ground import TESTS, missing, run_test

    return tuple(run_test(name, vehicle) for name in TESTS if not missing(name, vehicle))


@_study("laziness limit")
def laziness_limit(vehicle):
    """:func:`lazyveh_ctrl.laziness_limit` of the car on the Fiala tire, maneuver 2's ramp.

    Skipped (:class:`~lazyveh_ctrl.errors.ManeuverError`) for a car so stiff
    that its explicit solver would take more than
    :data:`LAZINESS_LIMIT_MAX_STEPS` steps.
    """
    from ..laziness import laziness_limit as limit
    from ..tires import Tire

    _check_not_stiff(vehicle)
    return limit(vehicle, tire=Tire("fiala", mu=LAZINESS_TIRE_MU), kind="steer")



# -- the steering loop (issue 20): a lazy actuator, its limits, margins, above v_c ------

#: The lazy actuator of the steering-loop study (issue 20's goals): delay 0.2 s, lag 0.1 s.
LOOP_ACTUATOR = {"T_d": 0.2, "tau_s": 0.1}
#: The lane change of the steering-loop study: the ``lane-change`` preset at 15 m/s
#: (times the speeds' scale) with a rate limit of 5 deg/s [m/s, rad/s].
LANE_CHANGE_SPEED = 15.0
LANE_CHANGE_RATE_LIMIT = math.radians(5.0)
#: The feed-forward laws of the lane change, each alone and with the LQR.
LANE_CHANGE_LAWS = ("static", "preview", "inverse")
#: Speeds of the steering loop's margins [m/s] (times the speeds' scale); the table's
#: delay margins are at the second.
LOOP_MARGIN_SPEEDS = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
#: The worn-plant runs, the law that ignores the actuator and the run above the critical
#: speed are sampled every 0.05 s (their max errors agree with 0.01 s to 3 digits); the
#: others at the default step, which the compensated law and the rate limit need (0.0307 m
#: and 1.61 m; 0.0374 m and 1.53 m at 0.05 s).
LOOP_COARSE_DT = 0.05
#: The run above the critical speed: at this factor on the oversteer car's v_c [-].
ABOVE_CRITICAL_FACTOR = 1.2


@functools.lru_cache(maxsize=4)
def _steering_loop(vehicle, v_road, v_worn, scale):
    # a pure function of the car and two speeds, cached per process: the table of the
    # same car in several runs of the report (and its tests) drives it once
    from .. import roads, steering
    from ..actuator import Actuator
    from ..feasibility import Limits
    from ..margins import loop_margins

    road2, lane = roads.chapter_road_2(), roads.Road.from_preset("lane-change")
    lazy = Actuator(**LOOP_ACTUATOR)
    worn = mismatched_plant(vehicle)
    ignores = _follow(vehicle, road2, v_road, law="inverse", actuator=lazy, compensate=False,
                      dt=LOOP_COARSE_DT)
    knows = _follow(vehicle, road2, v_road, law="inverse", actuator=lazy)
    worn_runs = {integral: _follow(vehicle, road2, v_worn, law="inverse", feedback="lqr",
                                   actuator=lazy, plant=worn, integral=integral,
                                   dt=LOOP_COARSE_DT) for integral in (False, True)}
    v_lane = LANE_CHANGE_SPEED * scale
    # the run that --steer-rate-max 5 enforces (the default steer limit too), at once
    limited = Actuator(delta_max=Limits().delta_max, delta_rate_max=LANE_CHANGE_RATE_LIMIT)
    # every feed-forward law, alone and with the LQR (the MPC's runs are in its tutorial)
    lanes = {(law, fb): _follow(vehicle, lane, v_lane, law=law, feedback=fb, actuator=limited)
             for law in LANE_CHANGE_LAWS for fb in (None, "lqr")}
    lane_runs = {fb: lanes["inverse", fb] for fb in (None, "lqr")}
    speeds = tuple(v * scale for v in LOOP_MARGIN_SPEEDS)
    margins = {
        "ideal actuator": loop_margins(vehicle, speeds, actuator=Actuator()),
        "lazy, LQR knows it": loop_margins(vehicle, speeds, actuator=lazy),
        "lazy, LQR knows it + integral": loop_margins(
            vehicle, speeds, actuator=lazy,
            design=steering.lqr_schedule(vehicle, actuator=lazy, integral=True)),
    }
    ignored = loop_margins(vehicle, speeds[3], actuator=lazy,
                           design=steering.lqr_schedule(vehicle))
    return {"v_x": v_road, "actuator": lazy.to_dict(),
            "inverse_ignores": ignores.max_cross_track_error,
            "inverse_compensated": knows.max_cross_track_error,
            "worn_plant": worn.to_dict(), "worn_v_x": v_worn,
            "worn_lqr": worn_runs[False].max_cross_track_error,
            "worn_lqr_integral": worn_runs[True].max_cross_track_error,
            "lane_change_v_x": v_lane, "lane_change_rate_limit": LANE_CHANGE_RATE_LIMIT,
            "lane_change_open_loop": lane_runs[None].max_cross_track_error,
            "lane_change_lqr": lane_runs["lqr"].max_cross_track_error,
            "lane_change_lqr_time_on_limit": lane_runs["lqr"].time_at_delta_rate_max,
            "lane_change_lqr_max_delta_cmd": lane_runs["lqr"].max_delta_cmd,
            **{f"lane_change_{law}_{'lqr' if fb else 'open_loop'}{part}": getattr(run, attr)
               for (law, fb), run in lanes.items() if law != "inverse"
               for part, attr in (("", "max_cross_track_error"),
                                  ("_time_on_limit", "time_at_delta_rate_max"))},
            "lane_change_open_loop_time_on_limit": lane_runs[None].time_at_delta_rate_max,
            "margin_speed": speeds[3],
            "delay_margin_ignores": float(ignored.delay_margin[0]),
            "margins": margins}


@_study("the steering loop with a lazy actuator")
def steering_loop(vehicle, speeds, road2, feedforward_laws):
    """Issue 20's goals on the car: a lazy actuator, its rate limit, the loop's margins.

    Road 2 at ``speeds.road2`` with the actuator of :data:`LOOP_ACTUATOR`: the
    inverse law on the ideal actuator (``feedforward_laws``' run), ignoring the
    lazy one and compensating it;
    inverse + LQR designed with it on the worn plant (:func:`mismatched_plant`),
    proportional and with integral action, at ``speeds.mismatch``. The ``lane-change`` preset at
    :data:`LANE_CHANGE_SPEED` (times ``speeds.scale``) with a 5 deg/s rate limit,
    each law of :data:`LANE_CHANGE_LAWS` alone and with the LQR (its anti-windup):
    the error and the fraction of the run on the limit. The margins of the
    inverse + LQR loop at :data:`LOOP_MARGIN_SPEEDS` (times the scale): the ideal
    actuator, and the lazy one with the LQR that knows it, and knows it with
    integral action (and the delay margin of the LQR that ignores it at the
    fourth speed). Cached per process (a pure function of the car and the
    speeds): about 1 CPU-s.
    """
    ideal = feedforward_laws[road2.name]["inverse"]
    return {**_steering_loop(vehicle, float(speeds.road2), float(speeds.mismatch),
                             float(speeds.scale)),
            "inverse_ideal": ideal.max_cross_track_error}


@functools.lru_cache(maxsize=2)
def _above_critical(car):
    from .. import roads
    from ..errors import DivergenceError
    from ..plant import critical_speeds

    road2 = roads.chapter_road_2()
    v_c = float(critical_speeds(car.params))
    v = ABOVE_CRITICAL_FACTOR * v_c
    held = _follow(car, road2, v, law="inverse", feedback="lqr", dt=LOOP_COARSE_DT)
    off = car.replace(cornering_stiffness_rear=0.98 * car.cornering_stiffness_rear)
    try:
        _follow(car, road2, v, law="inverse", plant=off, dt=LOOP_COARSE_DT)
        diverged = math.nan
    except DivergenceError as exc:
        diverged = exc.time
    return {"vehicle": car.name, "critical_speed": v_c, "v_x": v,
            "inverse_lqr": held.max_cross_track_error,
            "open_loop_plant": off.to_dict(), "open_loop_divergence_time": diverged}


@_study("above the critical speed")
def above_critical(vehicle, handling, basis):
    """An oversteer car at :data:`ABOVE_CRITICAL_FACTOR` x its critical speed on road 2.

    The car if it oversteers, else the ``oversteer-demo`` preset. Inverse + LQR
    (the inverse law needs no steady state), and the inverse law alone on a plant
    2 % off the model (C_a2 x 0.98), which diverges: the time it passes the
    divergence bound [s] (nan if it does not). Cached per process. None for a
    study of a car (``'car'`` basis), whose every run stays below
    :data:`~lazyveh_ctrl.plant.CRITICAL_FRACTION` of its critical speed.
    """
    if basis == "car":
        return None
    car = vehicle if math.isfinite(handling.critical_speed) else Vehicle.from_preset(
        "oversteer-demo")
    return _above_critical(car)

del _kind
