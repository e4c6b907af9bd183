r"""Feasibility of a road at a constant speed, within the limits of the linear model.

:func:`check_feasibility` reports whether a road can be driven at a constant
speed (or along a speed profile) within the limits of the linear model
(Sect. 1.3.3-1.3.4). One small check per limit, each returning
:class:`Finding` records (data: quantity, value, limit, unit, where):

- the curvature continuity of the joins (G2) and their position gaps (G0);
- the critical speed of an oversteer car (no steady state at or above it);
- the lateral acceleration :math:`|a_y|` against ``a_y_max`` (given, or
  the tire's: 0.5 g for the linear law, the saturating law's steady-state
  limit :math:`\approx \mu g`), relative to the road plane: on a banked
  road (:class:`lazyveh_ctrl.roads.Bank`) :math:`a_y = v_x^2\kappa +
  g\sin\phi`, what the tires must give;
- the static steer and its rate against ``delta_max`` and ``delta_rate_max``;
- the ICR map's speed range (:data:`ICR_V_X_RANGE`) for the needed ICR.

A :class:`FeasibilityReport` holds the findings; whoever prints them renders
them (:meth:`Finding.sentence`, which takes the printer's names for the
limits and angles in degrees). It needs numpy and the steady-state closed
forms only (no python-control), so ``lazyveh-ctrl road check`` starts fast;
:func:`lazyveh_ctrl.follow.follow_road` calls it before it simulates, with
the limits of a :class:`Limits`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from .core.conventions import DELTA_MAX, DELTA_RATE_MAX, LIMIT_RTOL, finite_or_none
from .core.model import GRAVITY, LINEAR_TIRE_A_Y
from .core.reprs import short_repr
from .errors import (
    CriticalSpeedError,
    InfeasibleICRError,
    LazyVehError,
    check_positive,
)
from .maps import ICR_V_X_RANGE, inverse_icr
from .plant import (
    CRITICAL_MARGIN,
    check_below_critical,
    check_speed,
    critical_speeds,
    roll_gains,
    steady_state_gains,
)
from .roads import Road
from .speed_profile import SpeedProfile
from .vehicle import Vehicle

__all__ = [
    "DELTA_MAX",
    "DELTA_RATE_MAX",
    "ICR_V_X_RANGE",
    "QUANTITIES",
    "FeasibilityReport",
    "Finding",
    "Limits",
    "a_y_limit",
    "check_feasibility",
]

_G2_TOL = 1e-9
#: Largest position gap at a join [m] (the segments are chained exactly: a
#: larger gap is a defect of the road).
_G0_TOL = 1e-6

#: What a :class:`Finding` can be about, and its unit.
QUANTITIES = {
    "curvature_jump": "1/m",      # G2: |jump| at a join above the tolerance
    "position_gap": "m",          # G0: a gap at a join
    "critical_speed": "m/s",      # a speed not below the critical speed
    "a_y": "m/s^2",               # required |a_y| = |v_x^2 kappa + g sin(phi)| above a_y_max
    "delta": "rad",               # static steer above delta_max
    "delta_rate": "rad/s",        # its rate above delta_rate_max (inf at a curvature jump)
    "icr_speed": "m/s",           # the needed ICR's speed outside the ICR map's range
}
#: The saturating tire laws' a_y limit sources (:func:`a_y_limit`).
_TIRE_SOURCES = ("fiala tire", "pacejka tire")


@dataclasses.dataclass(frozen=True)
class Finding:
    r"""One limit a road passes, or one defect of its joins: data, not prose.

    Attributes
    ----------
    quantity : str
        A key of :data:`QUANTITIES`.
    value : float
        The value that passes the limit, in ``unit`` (the largest magnitude;
        a curvature jump is signed; inf for the steer rate at a curvature
        jump).
    limit : float
        The limit, in ``unit``: the critical speed for ``'critical_speed'``,
        the bound of :data:`ICR_V_X_RANGE` passed for ``'icr_speed'``.
    unit : str
        SI unit of ``value`` and ``limit``.
    s : float or None
        Arc length [m] where it happens (where the limit is passed most);
        None where it has no one place (the steer rate at curvature jumps:
        see the jumps' findings).
    segment : int or None
        Index of the road segment holding ``s``, counted from 0 (for a join,
        the segment that starts there).
    v_x : float or None
        The speed there [m/s] (None for a join's defects).
    limit_name : str or None
        The argument of :func:`check_feasibility` that sets the limit
        (``'a_y_max'``, ``'delta_max'``, ``'delta_rate_max'``); None for a
        fixed limit.
    limit_source : str or None
        Where the a_y limit comes from (``'a_y_max'``, ``'linear tire'``,
        ``'fiala tire'``, ``'pacejka tire'``, see :func:`a_y_limit`); None
        for the other quantities.

    Examples
    --------
    >>> f = Finding("delta", 0.07, 0.05, "rad", s=120.0, segment=1, v_x=20.0,
    ...             limit_name="delta_max")
    >>> f.sentence()
    'static steer 0.07 rad exceeds delta_max 0.05 rad at s = 120 m (segment 1), v_x = 20 m/s'
    >>> f.sentence(names={"delta_max": "--steer-max"}, degrees=True)
    'static steer 4.011 deg exceeds --steer-max 2.865 deg at s = 120 m (segment 1), v_x = 20 m/s'
    """

    quantity: str
    value: float
    limit: float
    unit: str
    s: float | None = None
    segment: int | None = None
    v_x: float | None = None
    limit_name: str | None = None
    limit_source: str | None = None

    def to_dict(self) -> dict:
        """JSON-ready fields in SI units (inf as None) and the sentence."""
        return {"quantity": self.quantity, "value": finite_or_none(self.value),
                "limit": finite_or_none(self.limit), "unit": self.unit, "s": self.s,
                "segment": self.segment, "v_x": self.v_x, "limit_name": self.limit_name,
                "limit_source": self.limit_source, "sentence": self.sentence()}

    def sentence(self, names: Mapping[str, str] | None = None, degrees: bool = False) -> str:
        """The finding as one sentence.

        Parameters
        ----------
        names : mapping, optional
            The printer's names of the limits (``{"a_y_max": "--ay-max"}``);
            default the argument names of :func:`check_feasibility`.
        degrees : bool
            Angles in deg (deg/s) instead of rad (rad/s).

        Returns
        -------
        str
        """
        unit, value, limit = self.unit, self.value, self.limit
        if degrees and unit in ("rad", "rad/s"):
            unit, value, limit = unit.replace("rad", "deg"), math.degrees(value), \
                math.degrees(limit)
        name = (names or {}).get(self.limit_name, self.limit_name)
        at = "" if self.s is None else f" at s = {self.s:.6g} m (segment {self.segment})"
        speed = "" if self.v_x is None else f", v_x = {self.v_x:.4g} m/s"
        q = self.quantity
        if q == "curvature_jump":
            return (f"curvature jumps by {value:.6g} 1/m at the join at s = {self.s:.6g} m: "
                    "the steer must step there")
        if q == "position_gap":
            return f"position gap of {value:.3g} m at the join at s = {self.s:.6g} m"
        if q == "critical_speed":
            return (f"v_x = {value:.6g} m/s{at} is not below the critical speed {limit:.6g} "
                    f"m/s by a relative {CRITICAL_MARGIN:g}: no steady state")
        if q == "icr_speed":
            low, high = ICR_V_X_RANGE
            return (f"the needed ICR{at} is outside the ICR map: v_x = {value:.4g} m/s is "
                    f"outside its speeds {low:g} to {high:g} m/s")
        if self.limit_source in _TIRE_SOURCES:
            bound = f"the {self.limit_source}'s limit {limit:.4g} {unit}"
        else:
            bound = f"{name} {limit:.4g} {unit}"
        if q == "delta_rate" and math.isinf(value):
            return ("static steer rate is unbounded: the steer must step at a curvature jump "
                    f"({bound})")
        words = {"a_y": "required |a_y| =", "delta": "static steer",
                 "delta_rate": "static steer rate"}[q]
        return f"{words} {value:.4g} {unit} exceeds {bound}{at}{speed}"

    def __repr__(self) -> str:
        return short_repr(self, "quantity", "value", "limit", "unit", "s", "segment", "v_x")


@dataclasses.dataclass(frozen=True)
class Limits:
    """Limits of the linear model that a road must stay within (:func:`check_feasibility`).

    Attributes
    ----------
    a_y_max : float or None
        Lateral-acceleration limit [m/s^2]; default None: the tire's
        (:func:`a_y_limit`: 0.5 g, :data:`lazyveh_ctrl.core.model.LINEAR_TIRE_A_Y`,
        for the linear law).
    delta_max : float
        Steer limit [rad]; default :data:`DELTA_MAX`.
    delta_rate_max : float
        Steer-rate limit [rad/s]; default :data:`DELTA_RATE_MAX`.

    Raises
    ------
    OperatingPointError
        A limit that is not a finite number > 0 (the message names it and its unit).

    Examples
    --------
    >>> Limits(a_y_max=3.0).a_y_max
    3.0
    """

    a_y_max: float | None = None
    delta_max: float = DELTA_MAX
    delta_rate_max: float = DELTA_RATE_MAX

    def __post_init__(self):
        for name, unit in (("a_y_max", "m/s^2"), ("delta_max", "rad"),
                           ("delta_rate_max", "rad/s")):
            if name != "a_y_max" or self.a_y_max is not None:
                object.__setattr__(self, name, check_positive(name, getattr(self, name), unit))


def a_y_limit(vehicle: Vehicle, v_x: float = ICR_V_X_RANGE[0]) -> tuple[float, str]:
    r"""The lateral-acceleration limit of a car's tire [m/s^2], and its source.

    Parameters
    ----------
    vehicle : Vehicle
        The car, with its tire law.
    v_x : float
        A speed [m/s] for the handling diagram (the limit does not depend on it).

    Returns
    -------
    a_y_max : float
        0.5 g (:data:`lazyveh_ctrl.core.model.LINEAR_TIRE_A_Y`, the chapter's
        range of the linear model) for the linear law; for a saturating law
        the handling diagram's :attr:`~lazyveh_ctrl.nonlinear.HandlingDiagram.a_y_limit`,
        where the first axle reaches its peak force :math:`\mu F_z` at the
        static loads (:math:`\mu g` with equal friction at both axles).
    source : str
        ``'linear tire'``, ``'fiala tire'`` or ``'pacejka tire'``.

    Examples
    --------
    >>> from lazyveh_ctrl.tires import Tire
    >>> car = Vehicle.from_preset("chapter")
    >>> a_y_limit(car)
    (4.905, 'linear tire')
    >>> round(a_y_limit(car.replace(tire=Tire("fiala", mu=0.9)))[0], 6)   # mu g
    8.829
    """
    model = vehicle.tire.model
    if model == "linear":
        return LINEAR_TIRE_A_Y, "linear tire"
    from .nonlinear import handling_diagram

    return float(handling_diagram(vehicle, v_x, a_y=[0.0]).a_y_limit), f"{model} tire"


@dataclasses.dataclass(frozen=True)
class FeasibilityReport:
    r"""Whether a road can be driven at a constant speed (see :func:`check_feasibility`).

    Attributes
    ----------
    road_name, vehicle_name : str
    v_x : float or None
        Speed [m/s]; None along a speed profile (see ``v_x_samples``).
    s : ndarray
        Arc lengths sampled [m].
    kappa : ndarray
        Road curvature there [1/m].
    v_x_samples : ndarray
        Speed there [m/s] (constant, or the profile's).
    a_y : ndarray
        Required :math:`a_y = v_x^2\kappa + g\sin\phi` [m/s^2]: relative to
        the road plane, what the tires must give (:math:`v_x^2\kappa` on a
        flat road).
    delta : ndarray
        Static steer :math:`\kappa/S_\kappa(v_x)` [rad] (nan above the critical
        speed); on a banked road the steady state's on the rolled road,
        :func:`lazyveh_ctrl.plant.steady_state_steer`.
    delta_rate : ndarray
        Its rate :math:`v_x\,d\delta/ds` [rad/s] (inf at curvature jumps).
    v_x_max : float
        Highest constant speed with :math:`|a_y| \le` ``a_y_max`` [m/s] at
        every curved point (inf for a straight road; 0 where the bank alone
        asks more than the limit of a curve).
    max_delta, max_delta_rate, max_a_y : float
        Maxima of the absolute values [rad, rad/s, m/s^2].
    icr_within_map : bool
        The steady-state ICR needed at every curved point is reachable in
        the ICR map (:func:`lazyveh_ctrl.inverse_icr`) within the limits:
        its speed in :data:`ICR_V_X_RANGE` and no a_y or steer finding.
        The map is the flat road's: on a banked road it is not checked
        (False, and no finding).
    curvature_continuous : bool
        No curvature jump at a join (G2).
    max_curvature_jump : float
        Largest jump [1/m].
    limits : dict
        ``a_y_max`` [m/s^2] (the one used), ``delta_max`` [rad],
        ``delta_rate_max`` [rad/s].
    feasible : bool
        No findings.
    findings : tuple of Finding
        What passes a limit, in the order of the checks (joins, critical
        speed, a_y, steer, steer rate, ICR map).
    speed_profile : str or None
        Name of the speed profile checked (None at constant speed).
    limiting_s : float
        Arc length [m] where the road is closest to (or furthest past) a
        limit: the largest of :math:`|a_y|/a_{y,max}`,
        :math:`|\delta|/\delta_{max}`, :math:`|\dot\delta|/\dot\delta_{max}`.
    limiting_segment : int
        Index of the road segment holding ``limiting_s``.
    limiting_quantity : str
        Which limit that is: ``'a_y'``, ``'delta'`` or ``'delta_rate'``.
    a_y_limit_source : str
        Where ``limits['a_y_max']`` comes from: ``'a_y_max'`` (given), or
        the tire of the car that drives (:func:`a_y_limit`).
    phi : ndarray or None
        The road roll at ``s`` [rad] on a banked road (None on a flat one).
    """

    road_name: str
    vehicle_name: str
    v_x: float
    s: np.ndarray
    kappa: np.ndarray
    a_y: np.ndarray
    delta: np.ndarray
    delta_rate: np.ndarray
    v_x_max: float
    max_delta: float
    max_delta_rate: float
    max_a_y: float
    icr_within_map: bool
    curvature_continuous: bool
    max_curvature_jump: float
    limits: dict
    feasible: bool
    findings: tuple
    v_x_samples: np.ndarray | None = None
    speed_profile: str | None = None
    limiting_s: float = 0.0
    limiting_segment: int = 0
    limiting_quantity: str = "a_y"
    a_y_limit_source: str = "a_y_max"
    phi: np.ndarray | None = None

    @property
    def max_phi(self) -> float:
        """Largest road roll magnitude at the samples [rad] (0 on a flat road)."""
        return 0.0 if self.phi is None else float(np.max(np.abs(self.phi)))

    @property
    def warnings(self) -> list[str]:
        """The findings as sentences in SI units (:meth:`Finding.sentence`)."""
        return [f.sentence() for f in self.findings]

    def to_dict(self) -> dict:
        """JSON-ready summary in SI units (no arrays; inf as None)."""
        num = finite_or_none
        return {
            "road": self.road_name, "vehicle": self.vehicle_name, "v_x": self.v_x,
            "speed_profile": self.speed_profile,
            "v_x_max": num(self.v_x_max), "max_delta": num(self.max_delta),
            "max_delta_rate": num(self.max_delta_rate),
            "max_a_y": num(self.max_a_y),
            "max_phi": self.max_phi,
            "icr_within_map": bool(self.icr_within_map),
            "curvature_continuous": bool(self.curvature_continuous),
            "max_curvature_jump": num(self.max_curvature_jump),
            "limits": {k: num(v) for k, v in self.limits.items()},
            "a_y_limit_source": self.a_y_limit_source,
            "feasible": bool(self.feasible), "warnings": self.warnings,
            "findings": [f.to_dict() for f in self.findings],
            "limiting_segment": {"index": self.limiting_segment, "s": num(self.limiting_s),
                                 "quantity": self.limiting_quantity},
        }  # fmt: skip

    def __repr__(self) -> str:
        return short_repr(self, "road_name", "vehicle_name", "v_x", "feasible",
                          "limiting_quantity", "max_a_y", "max_delta",
                          "v_x_max", findings=len(self.findings))


@dataclasses.dataclass(frozen=True)
class _Samples:
    """The road sampled for the checks: where, how curved, how fast."""

    s: np.ndarray            # arc length [m]
    kappa: np.ndarray        # curvature [1/m]
    kappa_prime: np.ndarray  # d kappa / ds [1/m^2] of the segment
    segment: np.ndarray      # index of the segment holding s
    v_x: np.ndarray          # [m/s]
    phi: np.ndarray | None = None        # road roll [rad] (None: flat road)
    phi_prime: np.ndarray | None = None  # d phi / ds [rad/m]

    def where(self, i: int) -> dict:
        return {"s": float(self.s[i]), "segment": int(self.segment[i]),
                "v_x": float(self.v_x[i])}


#: Peak memory of :func:`check_feasibility` per road sample [bytes] (tracemalloc
#: measured 272 B at a constant speed, 296 B along a speed profile).
_SAMPLE_BYTES = 300


def _road_samples_s(road: Road, ds: float) -> np.ndarray:
    road.check_sampling(ds, "the road check", _SAMPLE_BYTES)  # the memory rule, first
    n = max(2, int(math.ceil(road.length / ds)) + 1)
    breaks = road.joins
    if road.banked:  # the roll's records too: its slope may jump there
        starts = np.array(road.bank.s)
        breaks = np.union1d(breaks, starts[(starts > 0.0) & (starts < road.length)])
    s = np.union1d(np.linspace(0.0, road.length, n), breaks)
    # both sides of each join
    return np.union1d(s, np.concatenate([breaks - 1e-9, breaks + 1e-9]))


def _sample(road: Road, ds: float, speed_of_s) -> _Samples:
    s = _road_samples_s(road, ds)
    kappa = np.asarray(road.evaluate(s).kappa, dtype=float)
    rate = np.array([(seg.curvature_end - seg.curvature_start) / seg.length
                     for seg in road.segments])
    segment = np.asarray(road.segment_index(s))
    kappa_prime = rate[segment]
    kappa_prime[(s < 0) | (s > road.length)] = 0.0
    if not road.banked:
        return _Samples(s, kappa, kappa_prime, segment, speed_of_s(s))
    phi, phi_prime = road.bank.evaluate(s, road.length)
    return _Samples(s, kappa, kappa_prime, segment, speed_of_s(s), phi, phi_prime)


def _over_limit(quantity: str, values, limit: float, smp: _Samples, limit_name: str,
                limit_source: str | None = None) -> list[Finding]:
    """A finding where ``max |values|`` passes ``limit`` by more than the round-off LIMIT_RTOL."""
    magnitude = np.abs(values)
    peak = float(np.max(magnitude))
    if not peak > limit * (1 + LIMIT_RTOL):
        return []
    return [Finding(quantity, peak, limit, QUANTITIES[quantity],
                    **smp.where(int(np.nanargmax(magnitude))), limit_name=limit_name,
                    limit_source=limit_source)]


def _check_joins(cont, k_abs: float) -> list[Finding]:
    """G2 (curvature jumps beyond a relative 1e-9 of the largest curvature) and G0 at each join."""
    tolerance = _G2_TOL * max(k_abs, 1e-300) + 1e-12
    out = [Finding("curvature_jump", float(jump), tolerance, "1/m", s=float(s_j),
                   segment=i + 1)
           for i, (s_j, jump) in enumerate(zip(cont.s, cont.curvature_jump, strict=True))
           if abs(jump) > tolerance]
    gaps = np.asarray(cont.position_gap, dtype=float)
    if gaps.size and float(np.max(gaps)) > _G0_TOL:
        i = int(np.argmax(gaps))
        out.append(Finding("position_gap", float(gaps[i]), _G0_TOL, "m", s=float(cont.s[i]),
                           segment=i + 1))
    return out


def _check_critical_speed(vehicle: Vehicle, smp: _Samples) -> list[Finding]:
    """A finding at the highest speed if a speed is not below the critical speed."""
    v_c = float(critical_speeds(vehicle.params))
    try:
        check_below_critical(smp.v_x, v_c, who=f"vehicle {vehicle.name or '(unnamed)'}")
    except CriticalSpeedError:
        return [Finding("critical_speed", float(np.max(smp.v_x)), v_c, "m/s",
                        **smp.where(int(np.argmax(smp.v_x))))]
    return []


def _static_steer(vehicle: Vehicle, smp: _Samples, profile: SpeedProfile | None,
                  s_profile) -> tuple[np.ndarray, np.ndarray]:
    r"""Static steer :math:`\kappa/S_\kappa` [rad] and its rate :math:`v_x\,d\delta/ds` [rad/s]."""
    s_kappa = np.asarray(steady_state_gains(vehicle, smp.v_x, "kappa"), dtype=float)
    steer = smp.kappa / s_kappa
    rate = smp.v_x * smp.kappa_prime / s_kappa
    if profile is not None:
        a_x = np.asarray(profile.acceleration(s_profile))
        rate = rate + smp.kappa * _inverse_curvature_gain_slope(vehicle, smp.v_x) * a_x
    if smp.phi is not None:
        # the roll acts as a steer K l g sin(phi) (plant.roll_gains): independent of the
        # speed, so its rate is v_x K l g cos(phi) phi'
        shift = -np.asarray(roll_gains(vehicle, smp.v_x, "kappa"), dtype=float) / s_kappa
        steer = steer + shift * np.sin(smp.phi)
        rate = rate + smp.v_x * shift * np.cos(smp.phi) * smp.phi_prime
    return steer, rate


def _inverse_curvature_gain_slope(vehicle: Vehicle, v_x) -> np.ndarray:
    r""":math:`d(1/S_\kappa)/dv_x = 2 l K v_x` [rad s], in closed form.

    Eqs. (1.40) and (1.31) give :math:`1/S_\kappa = l\,(1 + K v_x^2)`, with
    the wheelbase :math:`l = a_1 + a_2` and the stability factor :math:`K`:
    no difference quotient, so no speed outside the one asked for.
    """
    return 2.0 * vehicle.wheelbase * vehicle.stability_factor * np.asarray(v_x, dtype=float)


def _check_lateral_acceleration(a_y, a_y_max: float, source: str,
                                smp: _Samples) -> list[Finding]:
    """|a_y| = v_x^2 |kappa| within ``a_y_max`` [m/s^2]."""
    return _over_limit("a_y", a_y, a_y_max, smp, "a_y_max", source)


def _check_steer(steer, delta_max: float, smp: _Samples) -> list[Finding]:
    """|static steer| within ``delta_max`` [rad]."""
    return _over_limit("delta", steer, delta_max, smp, "delta_max")


def _check_steer_rate(steer_rate, delta_rate_max: float, continuous: bool,
                      smp: _Samples) -> list[Finding]:
    """|static steer rate| within ``delta_rate_max`` [rad/s]; unbounded at a curvature jump."""
    if not continuous:
        return [Finding("delta_rate", math.inf, delta_rate_max, "rad/s",
                        limit_name="delta_rate_max")]
    return _over_limit("delta_rate", steer_rate, delta_rate_max, smp, "delta_rate_max")


def _check_icr(vehicle: Vehicle, steer, smp: _Samples) -> list[Finding]:
    r"""The needed ICR (eqs. 1.78-1.79) in the ICR map's speeds, at the first curved point not.

    :func:`lazyveh_ctrl.inverse_icr` decides with :data:`ICR_V_X_RANGE`; the
    a_y and steer limits are their own checks. Where it refuses, bisection on
    the leading points finds the first point it refuses.
    """
    curved = np.flatnonzero(smp.kappa != 0.0)
    if not curved.size:
        return []
    beta = steady_state_gains(vehicle, smp.v_x[curved], "beta") * steer[curved]
    radius = 1.0 / smp.kappa[curved]
    x_0, y_0 = -radius * np.sin(beta), radius * np.cos(beta)

    def reachable(n: int) -> bool:
        try:
            inverse_icr(vehicle, x_0[:n], y_0[:n], v_x_range=ICR_V_X_RANGE,
                        a_y_max=None, delta_max=None)
        except InfeasibleICRError:
            return False
        return True

    if reachable(curved.size):
        return []
    ok, bad = 0, curved.size   # the first ok points are reachable, the first bad are not
    while bad - ok > 1:
        mid = (ok + bad) // 2
        ok, bad = (mid, bad) if reachable(mid) else (ok, mid)
    i = int(curved[bad - 1])
    v = float(smp.v_x[i])
    low, high = ICR_V_X_RANGE
    return [Finding("icr_speed", v, high if v > high else low, "m/s", **smp.where(i))]


def _sample_at_speed(road: Road, v_x, profile: SpeedProfile | None, ds: float):
    """The constant speed (None along a profile), the samples, and s clipped to the profile."""
    if profile is None:
        v = check_speed(v_x, single=True)
        return v, _sample(road, ds, lambda s: np.full(s.size, v)), None
    profile.check_covers(road)
    end = min(road.length, profile.length)
    smp = _sample(road, ds, lambda s: np.asarray(profile(np.clip(s, 0.0, end))))
    return None, smp, np.clip(smp.s, 0.0, end)


def _with_a_y_limit(limits: Limits, plants: list[Vehicle], v_x: float) -> tuple[Limits, str]:
    """``limits`` with the a_y limit used, and its source: given, else the plants' smallest."""
    if limits.a_y_max is not None:
        return limits, "a_y_max"
    a_lim, source = min((a_y_limit(p, v_x) for p in plants), key=lambda x: x[0])
    return dataclasses.replace(limits, a_y_max=a_lim), source


def _plants(vehicle: Vehicle, plant) -> list[Vehicle]:
    if plant is None:
        return [vehicle]
    plants = [plant] if isinstance(plant, Vehicle) else list(plant)
    if not plants or not all(isinstance(p, Vehicle) for p in plants):
        raise TypeError(f"plant must be a Vehicle or a non-empty sequence of Vehicle, got "
                        f"{plant!r}")
    return plants


def check_feasibility(vehicle: Vehicle, road: Road, v_x, *, a_y_max: float | None = None,
                      delta_max: float = DELTA_MAX, delta_rate_max: float = DELTA_RATE_MAX,
                      ds: float = 0.5, plant: Vehicle | Sequence[Vehicle] | None = None
                      ) -> FeasibilityReport:
    r"""Check a road at a constant speed, or along a speed profile, against the linear model.

    Parameters
    ----------
    vehicle : Vehicle
        The car whose linear model gives the static steer (the controller's model).
    road : Road
        The road.
    v_x : float or SpeedProfile
        Constant speed [m/s], finite and > 0, or the speed along the road.
    a_y_max : float, optional
        Lateral-acceleration limit [m/s^2]; default the tire's
        (:func:`a_y_limit` of ``plant``: 0.5 g for the linear law, about
        :math:`\mu g` for a saturating one; the smallest over several plants).
    delta_max : float
        Steer limit [rad]; default :data:`DELTA_MAX`.
    delta_rate_max : float
        Steer-rate limit [rad/s]; default :data:`DELTA_RATE_MAX`.
    ds : float
        Sampling step along the road [m].
    plant : Vehicle or sequence of Vehicle, optional
        The car(s) that drive the road, whose tire gives ``a_y_max`` when it
        is not given; default ``vehicle``.

    Returns
    -------
    FeasibilityReport
        Infeasible speeds (above the critical speed, or beyond a limit) are
        reported with ``feasible = False`` and a :class:`Finding` each, not
        raised; each names the arc length and the road segment where the
        limit is passed most, and ``limiting_segment`` the segment closest
        to a limit.

    Raises
    ------
    OperatingPointError
        If ``v_x`` is not finite and > 0, or a limit is not (:class:`Limits`).
    SpeedProfileError
        A profile that ends before the road.
    LazyVehError
        If ``ds`` is not finite and > 0.
    TypeError
        A ``plant`` that is not a Vehicle (or a sequence of them).

    Notes
    -----
    Required :math:`a_y = v_x^2\kappa(s)` (Sect. 1.3.4, :math:`a_c \approx
    v_x^2/R`), on a banked road relative to the road plane, :math:`a_y =
    v_x^2\kappa + g\sin\phi(s)`, and its static steer
    :math:`\kappa/S_\kappa + K l g\sin\phi` (the steady state on the rolled
    road, :func:`lazyveh_ctrl.plant.steady_state_steer`) with the rate term
    :math:`v_x K l g\cos\phi\,\phi'(s)`; static steer
    :math:`\delta = \kappa/S_\kappa(v_x)` (eq. 1.40) and its rate
    :math:`\dot\delta = v_x\,d\delta/ds`, which is
    :math:`v_x\kappa'(s)/S_\kappa` at a constant speed and gains
    :math:`v_x\kappa\,\frac{d(1/S_\kappa)}{dv_x}\frac{a_x}{v_x}` along a
    profile (:math:`dv_x/ds = a_x/v_x`; :math:`1/S_\kappa = l(1 + K v_x^2)` by
    eqs. 1.31 and 1.40, so :math:`d(1/S_\kappa)/dv_x = 2lKv_x`); highest constant speed
    :math:`\sqrt{a_{y,max}/\max|\kappa|}`. The ICR needed in steady state,
    :math:`x_0 = -R\sin\beta`, :math:`y_0 = R\cos\beta` with :math:`\beta =
    S_\beta\delta` (eqs. 1.78-1.79), must be reachable in the ICR map
    (Fig. 1.17) with speeds in :data:`ICR_V_X_RANGE`. A value passes its
    limit when it exceeds it by more than the relative round-off
    :data:`lazyveh_ctrl.core.conventions.LIMIT_RTOL`.

    Examples
    --------
    >>> from lazyveh_ctrl import roads
    >>> car = Vehicle.from_preset("chapter")
    >>> rep = check_feasibility(car, roads.chapter_road_1(), 20.0)
    >>> rep.feasible, [f.quantity for f in rep.findings], rep.a_y_limit_source
    (False, ['a_y'], 'linear tire')
    >>> f = rep.findings[0]
    >>> round(f.value, 3), f.limit, f.segment   # 20^2/80 m/s^2 on the arc, segment 2
    (5.0, 4.905, 2)
    """
    profile = v_x if isinstance(v_x, SpeedProfile) else None
    limits = Limits(a_y_max, delta_max, delta_rate_max)
    ds = check_positive("ds", ds, "m", LazyVehError)
    plants = _plants(vehicle, plant)
    v, smp, s_profile = _sample_at_speed(road, v_x, profile, ds)
    limits, source = _with_a_y_limit(limits, plants, float(np.max(smp.v_x)))
    k_abs = float(np.max(np.abs(smp.kappa)))
    v_x_max = math.sqrt(limits.a_y_max / k_abs) if k_abs > 0 else math.inf
    a_y = smp.v_x**2 * smp.kappa
    if smp.phi is not None:
        # relative to the road plane: gravity along it takes part of the turn (or adds)
        a_y = a_y + GRAVITY * np.sin(smp.phi)
        curved = smp.kappa != 0.0
        if curved.any():
            room = (limits.a_y_max - GRAVITY * np.sin(smp.phi[curved])
                    * np.sign(smp.kappa[curved])) / np.abs(smp.kappa[curved])
            v_x_max = math.sqrt(max(0.0, float(np.min(room))))
    cont = road.continuity()
    jumps = np.abs(np.asarray(cont.curvature_jump, dtype=float))
    findings = _check_joins(cont, k_abs)
    continuous = not any(f.quantity == "curvature_jump" for f in findings)
    critical = _check_critical_speed(vehicle, smp)
    findings += critical
    findings += _check_lateral_acceleration(a_y, limits.a_y_max, source, smp)
    usage = {"a_y": np.abs(a_y) / limits.a_y_max}
    if critical:
        steer = steer_rate = np.full_like(smp.kappa, np.nan)
        max_delta = max_rate = math.nan
    else:
        steer, steer_rate = _static_steer(vehicle, smp, profile, s_profile)
        max_delta = float(np.max(np.abs(steer)))
        max_rate = float(np.max(np.abs(steer_rate))) if continuous else math.inf
        findings += _check_steer(steer, limits.delta_max, smp)
        findings += _check_steer_rate(steer_rate, limits.delta_rate_max, continuous, smp)
        usage["delta"] = np.abs(steer) / limits.delta_max
        usage["delta_rate"] = np.abs(steer_rate) / limits.delta_rate_max
        if smp.phi is None:  # the ICR map is the flat road's (Fig. 1.17)
            findings += _check_icr(vehicle, steer, smp)
    quantity = max(usage, key=lambda q: float(np.max(usage[q])))
    i_lim = int(np.argmax(usage[quantity]))
    icr_ok = not critical and smp.phi is None and not any(
        f.quantity in ("a_y", "delta", "icr_speed") for f in findings)
    return FeasibilityReport(
        road_name=road.name, vehicle_name=vehicle.name, v_x=v, s=smp.s, kappa=smp.kappa,
        a_y=a_y, delta=steer, delta_rate=steer_rate, v_x_max=v_x_max,
        max_delta=max_delta, max_delta_rate=max_rate,
        max_a_y=float(np.max(np.abs(a_y))), icr_within_map=icr_ok,
        curvature_continuous=continuous,
        max_curvature_jump=float(np.max(jumps)) if jumps.size else 0.0,
        limits=dataclasses.asdict(limits), feasible=not findings, findings=tuple(findings),
        v_x_samples=smp.v_x, speed_profile=None if profile is None else profile.name,
        limiting_s=float(smp.s[i_lim]), limiting_segment=int(smp.segment[i_lim]),
        limiting_quantity=quantity, a_y_limit_source=source, phi=smp.phi)
