r"""Where a steering law stops following a road: :func:`failure_level`.

A study beside :func:`lazyveh_ctrl.sweep` (:mod:`lazyveh_ctrl.robustness`)
and :func:`lazyveh_ctrl.laziness_limit` (:mod:`lazyveh_ctrl.laziness`): it
raises a constant speed, or the :math:`a_{y,max}` of a ``limit`` speed
profile, until :func:`lazyveh_ctrl.follow_road` drives the car off the road
(:meth:`lazyveh_ctrl.follow.FollowResult.left_road`), and compares the level
with the linear model's road check.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from .core.conventions import FEEDBACKS, LAWS, finite_or_none
from .core.reprs import short_repr
from .errors import LazyVehError, ManeuverError, check_option, check_positive
from .feasibility import check_feasibility
from .follow import LANE_HALF_WIDTH, follow_road
from .roads import Road
from .vehicle import Vehicle

__all__ = ["FAILURE_KINDS", "FailureLevel", "failure_level"]

#: The kinds of level :func:`failure_level` raises: a constant speed [m/s], or the
#: ``a_y_max`` [m/s^2] of a ``limit`` speed profile.
FAILURE_KINDS = ("speed", "a_y_max")


@dataclasses.dataclass(frozen=True)
class FailureLevel:
    r"""Where a steering law stops following a road (:func:`failure_level`).

    Attributes
    ----------
    law : str
    feedback : str or None
    kind : {'speed', 'a_y_max'}
        What was raised: a constant speed [m/s], or the ``a_y_max`` [m/s^2] of
        the ``limit`` profile.
    levels : ndarray
        The levels run, increasing [m/s or m/s^2].
    max_cross_track_error : ndarray
        The run's max :math:`|e|` at each level [m] (inf where the run left
        every bound: a spin or an overflow).
    lane_half_width : float
        The bound [m] past which the car has left the road
        (:meth:`~lazyveh_ctrl.follow.FollowResult.left_road`).
    failed_at : float or None
        The lowest level run whose error passes the bound (refined by
        bisection to ``tolerance``); None if the car stays on the road at
        every level.
    on_road_up_to : float
        The highest level below ``failed_at`` (or the highest run) at which
        the car stays on the road; 0 if it leaves the road already at the
        lowest level run (then ``failed_at`` is that level, an upper bound).
    predicted : float
        The linear model's prediction: the highest level at which the nominal
        road check (:func:`lazyveh_ctrl.feasibility.check_feasibility` on the
        controller's model, default limits, so :math:`a_{y,max}` = 0.5 g) passes.
    """

    law: str
    feedback: str | None
    kind: str
    levels: np.ndarray
    max_cross_track_error: np.ndarray
    lane_half_width: float
    failed_at: float | None
    on_road_up_to: float
    predicted: float

    def to_dict(self) -> dict:
        """The levels and the verdict as JSON numbers (SI units)."""
        return {"law": self.law, "feedback": self.feedback or "none", "kind": self.kind,
                "levels": self.levels.tolist(),
                "max_cross_track_error": finite_or_none(self.max_cross_track_error),
                "lane_half_width": self.lane_half_width, "failed_at": self.failed_at,
                "on_road_up_to": self.on_road_up_to, "predicted": self.predicted}

    def __repr__(self) -> str:
        return short_repr(self, "law", "feedback", "kind", "failed_at", "on_road_up_to",
                          "predicted", "lane_half_width")


def _level_run(vehicle, road, plant, kind, level, law, feedback, dt, profile_limits,
               lane_half_width):
    from . import speed_profile

    if kind == "speed":
        v = level
    else:
        v = speed_profile.limit(vehicle, road, a_y_max=level, **profile_limits)
    res = follow_road(vehicle, road, v, law=law, feedback=feedback, plant=plant,
                      check=False, dt=dt)
    e = float(res.max_cross_track_error)
    return (e if math.isfinite(e) else math.inf), res.left_road(lane_half_width)


def failure_level(vehicle: Vehicle, road: Road, levels, *, plant: Vehicle | None = None,
                  law: str = "static", feedback: str | None = None, kind: str = "speed",
                  lane_half_width: float = LANE_HALF_WIDTH, tolerance: float = 0.1,
                  dt: float = 0.02, a_x_min: float = -3.0, a_x_max: float = 2.0,
                  v_x_max: float | None = None) -> FailureLevel:
    r"""Raise the speed, or the a_y of a speed profile, until a law drives the car off the road.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model (linear: the laws and the LQR use it).
    road : Road
        The road.
    levels : array_like
        Increasing levels to run: constant speeds [m/s] (``kind='speed'``) or
        ``a_y_max`` values [m/s^2] of the ``limit`` profile (``kind='a_y_max'``).
    plant : Vehicle, optional
        The simulated car, typically with a saturating tire (``Vehicle.tire``);
        default ``vehicle``.
    law, feedback
        As :func:`follow_road`.
    kind : {'speed', 'a_y_max'}
        What the levels are.
    lane_half_width : float
        The car has left the road when its cross-track error passes this
        bound [m] (:meth:`~lazyveh_ctrl.follow.FollowResult.left_road`; default
        :data:`lazyveh_ctrl.follow.LANE_HALF_WIDTH`).
    tolerance : float
        Bisection between the last level on the road and the first off it,
        down to this width [m/s or m/s^2].
    dt : float
        Output step of the runs [s].
    a_x_min, a_x_max, v_x_max : float
        The other limits of the ``limit`` profile [m/s^2, m/s^2, m/s]
        (``kind='a_y_max'``); ``v_x_max`` defaults to 40 m/s, or 95 % of an
        oversteer ``vehicle``'s critical speed if lower.

    Returns
    -------
    FailureLevel

    Raises
    ------
    OptionError
        An unknown ``kind``, ``law`` or ``feedback``.
    ManeuverError
        Levels that are not finite, > 0 and increasing (or speeds at or above
        the critical speed of an oversteer ``vehicle``), or a bad ``tolerance``.

    Notes
    -----
    Every run skips the nominal road check (it is the prediction compared
    with). The prediction is the highest level at which the check passes on
    the controller's model, by bisection to ``tolerance``: at a constant speed
    this is about :math:`\sqrt{a_{y,max}/\max|\kappa|}` with
    :math:`a_{y,max}` = 0.5 g; along the profile it is 0.5 g itself.
    """
    check_option("kind", kind, FAILURE_KINDS)
    check_option("law", law, LAWS)
    check_option("feedback", feedback, FEEDBACKS)
    lv = np.asarray(levels, dtype=float)
    unit = "m/s" if kind == "speed" else "m/s^2"
    if lv.ndim != 1 or lv.size < 1 or not np.all(np.isfinite(lv) & (lv > 0)) \
            or np.any(np.diff(lv) <= 0):
        raise ManeuverError(f"levels must be finite, > 0 and increasing {unit}, got "
                            f"{np.asarray(levels).tolist()!r}")
    tol = check_positive("tolerance", tolerance, unit, ManeuverError)
    bound = check_positive("lane_half_width", lane_half_width, "m", ManeuverError)
    from .plant import CRITICAL_FRACTION, check_below_critical, critical_speeds

    v_c = float(critical_speeds(vehicle.params))
    if kind == "speed":
        check_below_critical(lv[-1], v_c, name="levels",
                             who=f"the controller's model {vehicle.name or '(unnamed)'}",
                             why="(the laws need its steady state)")
    if v_x_max is None:
        v_x_max = min(40.0, CRITICAL_FRACTION * v_c)
    prof = {"a_x_min": a_x_min, "a_x_max": a_x_max, "v_x_max": v_x_max}
    run = functools.partial(_level_run, vehicle, road, plant, kind, law=law,
                            feedback=feedback, dt=dt, profile_limits=prof,
                            lane_half_width=bound)
    tried, errors, left = [], [], []

    def attempt(level):
        tried.append(level)
        e, off = run(level=level)
        errors.append(e)
        left.append(off)
        return off

    failed = None
    for level in lv.tolist():
        if attempt(level):
            failed = level
            break
    on_road = [lvl for lvl, off in zip(tried, left, strict=True) if not off]
    low = on_road[-1] if on_road else None
    if failed is not None and low is not None:
        high = failed
        while high - low > tol:
            mid = 0.5 * (low + high)
            if attempt(mid):
                high = mid
            else:
                low = mid
        failed = high
    order = np.argsort(tried)

    def feasible(level):
        from . import speed_profile

        v = level if kind == "speed" else speed_profile.limit(vehicle, road, a_y_max=level,
                                                              **prof)
        try:
            return check_feasibility(vehicle, road, v).feasible
        except LazyVehError:
            return False

    lo_p, hi_p = 0.0, float(lv[-1])
    if feasible(hi_p):
        predicted = hi_p
    else:
        lo_p = next((x for x in lv[::-1] if feasible(float(x))), 0.0)
        hi_p = float(lv[lv > lo_p][0]) if np.any(lv > lo_p) else hi_p
        while hi_p - lo_p > tol:
            mid = 0.5 * (lo_p + hi_p)
            lo_p, hi_p = (mid, hi_p) if feasible(mid) else (lo_p, mid)
        predicted = lo_p
    return FailureLevel(law=law, feedback=feedback, kind=kind,
                        levels=np.asarray(tried)[order],
                        max_cross_track_error=np.asarray(errors)[order],
                        lane_half_width=bound, failed_at=failed,
                        on_road_up_to=float(low) if low is not None else 0.0,
                        predicted=float(predicted))