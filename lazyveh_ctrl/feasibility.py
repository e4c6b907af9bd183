r"""Feasibility of a road at a constant speed, within the limits of the linear model.

:func:`check_feasibility` reports whether a road can be driven at a constant
speed within the limits of the linear model (Sect. 1.3.3-1.3.4): the
lateral acceleration, the static steer and its rate, the curvature
continuity of the joins, and whether the needed ICR lies in the ICR map.
It needs numpy and the steady-state closed forms only (no python-control),
so ``lazyveh-ctrl road check`` starts fast; :func:`lazyveh_ctrl.follow.follow_road`
calls it before it simulates, with the limits of a :class:`Limits`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .core.conventions import LIMIT_RTOL, finite_or_none
from .core.model import LINEAR_TIRE_A_Y
from .errors import (
    CriticalSpeedError,
    InfeasibleICRError,
    LazyVehError,
    check_positive,
)
from .maps import inverse_icr
from .plant import check_speed, steady_state_gains
from .roads import Road
from .speed_profile import SpeedProfile
from .vehicle import Vehicle

__all__ = [
    "DELTA_MAX",
    "DELTA_RATE_MAX",
    "ICR_V_X_RANGE",
    "FeasibilityReport",
    "Limits",
    "check_feasibility",
]

#: Default steer limit [rad]: 30 deg, a road-car steer lock (not from the chapter).
DELTA_MAX = math.radians(30.0)
#: Default steer-rate limit [rad/s]: 30 deg/s at the road wheels, about
#: 500 deg/s at a 16:1 hand wheel (not from the chapter).
DELTA_RATE_MAX = math.radians(30.0)
#: Range of v_x of the ICR map the needed ICR must stay in [m/s] (the
#: ``v_x_range`` of :func:`lazyveh_ctrl.inverse_icr`).
ICR_V_X_RANGE = (1.0, 60.0)
_G2_TOL = 1e-9


@dataclasses.dataclass(frozen=True)
class Limits:
    """Limits of the linear model that a road must stay within (:func:`check_feasibility`).

    Attributes
    ----------
    a_y_max : float
        Lateral-acceleration limit [m/s^2]; default
        :data:`lazyveh_ctrl.core.model.LINEAR_TIRE_A_Y` (0.5 g, the chapter's
        linear-tire range).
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

    a_y_max: float = LINEAR_TIRE_A_Y
    delta_max: float = DELTA_MAX
    delta_rate_max: float = DELTA_RATE_MAX

    def __post_init__(self):
        for name, unit in (("a_y_max", "m/s^2"), ("delta_max", "rad"),
                           ("delta_rate_max", "rad/s")):
            object.__setattr__(self, name, check_positive(name, getattr(self, name), unit))


@dataclasses.dataclass(frozen=True)
class FeasibilityReport:
    r"""Whether a road can be driven at a constant speed (see :func:`check_feasibility`).

    Attributes
    ----------
    road_name, vehicle_name : str
    v_x : float or None
        Speed [m/s]; None along a speed profile (see ``speed``).
    s : ndarray
        Arc lengths sampled [m].
    kappa : ndarray
        Road curvature there [1/m].
    speed : ndarray
        Speed there [m/s] (constant, or the profile's).
    lateral_acceleration : ndarray
        Required :math:`a_y = v_x^2\kappa` [m/s^2].
    steer : ndarray
        Static steer :math:`\kappa/S_\kappa(v_x)` [rad] (nan above the critical speed).
    steer_rate : ndarray
        Its rate :math:`v_x\,d\delta/ds` [rad/s] (inf at curvature jumps).
    max_speed : float
        Highest constant speed with :math:`|a_y| \le` ``a_y_max`` [m/s] (inf for a straight road).
    max_steer, max_steer_rate, max_lateral_acceleration : float
        Maxima of the absolute values [rad, rad/s, m/s^2].
    icr_within_map : bool
        The steady-state ICR needed at every curved point is reachable in
        the ICR map (:func:`lazyveh_ctrl.inverse_icr`) within the limits.
    curvature_continuous : bool
        No curvature jump at a join (G2).
    max_curvature_jump : float
        Largest jump [1/m].
    limits : dict
        ``a_y_max`` [m/s^2], ``delta_max`` [rad], ``delta_rate_max`` [rad/s].
    feasible : bool
    warnings : list of str
    speed_profile : str or None
        Name of the speed profile checked (None at constant speed).
    limiting_s : float
        Arc length [m] where the road is closest to (or furthest past) a
        limit: the largest of :math:`|a_y|/a_{y,max}`,
        :math:`|\delta|/\delta_{max}`, :math:`|\dot\delta|/\dot\delta_{max}`.
    limiting_segment : int
        Index of the road segment holding ``limiting_s``.
    limiting_quantity : str
        Which limit that is: ``'a_y'``, ``'steer'`` or ``'steer_rate'``.
    """

    road_name: str
    vehicle_name: str
    v_x: float
    s: np.ndarray
    kappa: np.ndarray
    lateral_acceleration: np.ndarray
    steer: np.ndarray
    steer_rate: np.ndarray
    max_speed: float
    max_steer: float
    max_steer_rate: float
    max_lateral_acceleration: float
    icr_within_map: bool
    curvature_continuous: bool
    max_curvature_jump: float
    limits: dict
    feasible: bool
    warnings: list
    speed: np.ndarray | None = None
    speed_profile: str | None = None
    limiting_s: float = 0.0
    limiting_segment: int = 0
    limiting_quantity: str = "a_y"

    def to_dict(self) -> dict:
        """JSON-ready summary in SI units (no arrays; inf as None)."""
        num = finite_or_none
        return {
            "road": self.road_name, "vehicle": self.vehicle_name, "v_x": self.v_x,
            "speed_profile": self.speed_profile,
            "max_speed": num(self.max_speed), "max_steer": num(self.max_steer),
            "max_steer_rate": num(self.max_steer_rate),
            "max_lateral_acceleration": num(self.max_lateral_acceleration),
            "icr_within_map": bool(self.icr_within_map),
            "curvature_continuous": bool(self.curvature_continuous),
            "max_curvature_jump": num(self.max_curvature_jump),
            "limits": {k: num(v) for k, v in self.limits.items()},
            "feasible": bool(self.feasible), "warnings": list(self.warnings),
            "limiting_segment": {"index": self.limiting_segment, "s": num(self.limiting_s),
                                 "quantity": self.limiting_quantity},
        }  # fmt: skip


def _road_samples_s(road: Road, ds: float) -> np.ndarray:
    n = max(2, int(math.ceil(road.length / ds)) + 1)
    s = np.union1d(np.linspace(0.0, road.length, n), road.joins)
    # both sides of each join
    return np.union1d(s, np.concatenate([road.joins - 1e-9, road.joins + 1e-9]))


def check_feasibility(vehicle: Vehicle, road: Road, v_x, *, a_y_max: float = LINEAR_TIRE_A_Y,
                      delta_max: float = DELTA_MAX, delta_rate_max: float = DELTA_RATE_MAX,
                      ds: float = 0.5) -> FeasibilityReport:
    r"""Check a road at a constant speed, or along a speed profile, against the linear model.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    road : Road
        The road.
    v_x : float or SpeedProfile
        Constant speed [m/s], finite and > 0, or the speed along the road.
    a_y_max : float
        Lateral-acceleration limit [m/s^2]; default 0.5 g (the chapter's).
    delta_max : float
        Steer limit [rad]; default :data:`DELTA_MAX`.
    delta_rate_max : float
        Steer-rate limit [rad/s]; default :data:`DELTA_RATE_MAX`.
    ds : float
        Sampling step along the road [m].

    Returns
    -------
    FeasibilityReport
        Infeasible speeds (above the critical speed, or beyond a limit) are
        reported with ``feasible = False`` and a warning each, not raised;
        each warning names the arc length and the road segment where the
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

    Notes
    -----
    Required :math:`a_y = v_x^2\kappa(s)` (Sect. 1.3.4, :math:`a_c \approx
    v_x^2/R`); static steer :math:`\delta = \kappa/S_\kappa(v_x)` (eq. 1.40)
    and its rate :math:`\dot\delta = v_x\,d\delta/ds`, which is
    :math:`v_x\kappa'(s)/S_\kappa` at a constant speed and gains
    :math:`v_x\kappa\,\frac{d(1/S_\kappa)}{dv_x}\frac{a_x}{v_x}` along a
    profile (:math:`dv_x/ds = a_x/v_x`); highest constant speed
    :math:`\sqrt{a_{y,max}/\max|\kappa|}`. The ICR needed in steady state,
    :math:`x_0 = -R\sin\beta`, :math:`y_0 = R\cos\beta` with :math:`\beta =
    S_\beta\delta` (eqs. 1.78-1.79), must be reachable in the ICR map
    (Fig. 1.17) with speeds in :data:`ICR_V_X_RANGE` and the limits above.
    """
    profile = v_x if isinstance(v_x, SpeedProfile) else None
    limits = Limits(a_y_max, delta_max, delta_rate_max)
    a_y_max, delta_max, delta_rate_max = limits.a_y_max, limits.delta_max, limits.delta_rate_max
    ds = check_positive("ds", ds, "m", LazyVehError)
    s = _road_samples_s(road, ds)
    smp = road.evaluate(s)
    kappa = np.asarray(smp.kappa, dtype=float)
    if profile is None:
        v = check_speed(v_x, single=True)
        speed = np.full(s.size, v)
        where = ""
    else:
        profile.check_covers(road)
        v = None
        speed = np.asarray(profile(np.clip(s, 0.0, min(road.length, profile.length))))
        where = f" along the speed profile {profile.name or '(unnamed)'}"
    k_abs = float(np.max(np.abs(kappa)))
    max_speed = math.sqrt(a_y_max / k_abs) if k_abs > 0 else math.inf
    a_y = speed**2 * kappa
    warnings_: list[str] = []
    cont = road.continuity()
    jumps = np.abs(np.asarray(cont.curvature_jump, dtype=float))
    kscale = max(k_abs, 1e-300)
    g2 = bool(np.all(jumps <= _G2_TOL * kscale + 1e-12))
    max_jump = float(np.max(jumps)) if jumps.size else 0.0
    if not g2:
        for sj, jump in zip(cont.s, cont.curvature_jump, strict=True):
            if abs(jump) > _G2_TOL * kscale + 1e-12:
                warnings_.append(f"curvature jumps by {float(jump):.6g} 1/m at the join at "
                                 f"s = {float(sj):.6g} m: the steer must step there")
    if np.any(np.asarray(cont.position_gap) > 1e-6):
        warnings_.append(f"position gap of {float(np.max(cont.position_gap)):.3g} m at a join")
    rate_s = np.array([seg.curvature_end - seg.curvature_start for seg in road.segments]) \
        / np.array([seg.length for seg in road.segments])
    seg_index = np.clip(np.searchsorted(np.append(0.0, np.cumsum(
        [seg.length for seg in road.segments])), s, side="right") - 1, 0, len(road.segments) - 1)
    kappa_prime = rate_s[seg_index]
    kappa_prime[(s < 0) | (s > road.length)] = 0.0
    try:
        s_kappa = np.asarray(steady_state_gains(vehicle, speed, "kappa"), dtype=float)
        steer = kappa / s_kappa
        steer_rate = speed * kappa_prime / s_kappa
        if profile is not None:
            # d(1/S_kappa)/dv_x by a central difference (1/S_kappa is smooth, quadratic in v_x)
            h = 1e-4 * speed
            inv_up = 1.0 / steady_state_gains(vehicle, speed + h, "kappa")
            inv_dn = 1.0 / steady_state_gains(vehicle, speed - h, "kappa")
            a_x = np.asarray(profile.acceleration(np.clip(s, 0.0, min(road.length,
                                                                     profile.length))))
            steer_rate = steer_rate + kappa * (inv_up - inv_dn) / (2 * h) * a_x
        max_steer = float(np.max(np.abs(steer)))
        max_rate = math.inf if not g2 else float(np.max(np.abs(steer_rate)))
    except CriticalSpeedError as e:
        steer = np.full_like(kappa, np.nan)
        steer_rate = np.full_like(kappa, np.nan)
        max_steer = max_rate = math.nan
        warnings_.append(str(e))

    def at(values) -> str:
        i = int(np.nanargmax(np.abs(values)))
        return f" at s = {s[i]:.6g} m (segment {int(seg_index[i])})"

    max_ay = float(np.max(np.abs(a_y)))
    over_ay = max_ay > a_y_max * (1 + LIMIT_RTOL)
    over_steer = max_steer > delta_max * (1 + LIMIT_RTOL)
    over_rate = max_rate > delta_rate_max * (1 + LIMIT_RTOL)
    if over_ay:
        warnings_.append(f"required |a_y| = {max_ay:.4g} m/s^2{where} exceeds a_y_max = "
                         f"{a_y_max:.4g} m/s^2{at(a_y)}; highest constant speed "
                         f"{max_speed:.4g} m/s")
    if over_steer:
        warnings_.append(f"static steer {max_steer:.4g} rad exceeds delta_max = "
                         f"{delta_max:.4g} rad{at(steer)}")
    if over_rate:
        # unbounded at a curvature jump: the jumps were named above
        warnings_.append(f"static steer rate {max_rate:.4g} rad/s exceeds delta_rate_max = "
                         f"{delta_rate_max:.4g} rad/s" + (at(steer_rate) if g2 else ""))
    usage = {"a_y": np.abs(a_y) / a_y_max}
    if math.isfinite(max_steer):
        usage["steer"] = np.abs(steer) / delta_max
        usage["steer_rate"] = np.abs(steer_rate) / delta_rate_max
    quantity = max(usage, key=lambda q: float(np.max(usage[q])))
    i_lim = int(np.argmax(usage[quantity]))
    icr_ok = False
    if math.isfinite(max_steer):
        curved = kappa != 0.0
        if not np.any(curved):
            icr_ok = True
        else:
            beta = steady_state_gains(vehicle, speed[curved], "beta") * steer[curved]
            radius = 1.0 / kappa[curved]
            try:
                inverse_icr(vehicle, -radius * np.sin(beta), radius * np.cos(beta),
                            v_x_range=ICR_V_X_RANGE, a_y_max=a_y_max, delta_max=delta_max)
                icr_ok = True
            except InfeasibleICRError as e:
                warnings_.append(f"needed ICR outside the ICR map: {e}")
    feasible = (not over_ay and math.isfinite(max_steer) and not over_steer
                and not over_rate and icr_ok and g2)
    return FeasibilityReport(
        road_name=road.name, vehicle_name=vehicle.name, v_x=v, s=s, kappa=kappa,
        lateral_acceleration=a_y, steer=steer, steer_rate=steer_rate, max_speed=max_speed,
        max_steer=max_steer, max_steer_rate=max_rate, max_lateral_acceleration=max_ay,
        icr_within_map=icr_ok, curvature_continuous=g2, max_curvature_jump=max_jump,
        limits=dataclasses.asdict(limits),
        feasible=bool(feasible), warnings=warnings_, speed=speed,
        speed_profile=None if profile is None else profile.name,
        limiting_s=float(s[i_lim]), limiting_segment=int(seg_index[i_lim]),
        limiting_quantity=quantity)
