r"""Speed profiles: the forward speed :math:`v_x` as a function of arc length along a road.

A :class:`SpeedProfile` is a table of knots :math:`(s_i, v_i)` with one of two
interpolations:

``"linear"``
    :math:`v_x` linear in :math:`s` between knots (a table a user writes);
``"constant-acceleration"``
    :math:`v_x^2` linear in :math:`s`: the longitudinal acceleration
    :math:`a_x = v_x\,dv_x/ds = \tfrac12\,d(v_x^2)/ds` is constant on each
    piece (what :func:`limit` builds, so that its limits hold exactly between
    knots).

Both have exact travel times: a reference point that moves along the road at
the profile speed, :math:`ds/dt = v_x(s)`, :math:`s(0) = 0`, is at
:meth:`SpeedProfile.arc_length` ``(t)`` and reaches ``s`` at
:meth:`SpeedProfile.time` ``(s)``.

The chapter's lateral model (eq. 1.14) has no :math:`a_x` term; a profile
changes the speed the model sees, nothing else.

Examples
--------
>>> from lazyveh_ctrl import Vehicle, roads, speed_profile
>>> car = Vehicle.from_preset("chapter")
>>> prof = speed_profile.limit(car, roads.chapter_road_1(), a_y_max=4.0, a_x_min=-3.0,
...                            a_x_max=2.0, v_x_max=30.0)
>>> bool(prof.v_x.max() <= 30.0), prof.interpolation
(True, 'constant-acceleration')
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from .core.conventions import LONGITUDINAL_LIMITS
from .core.reprs import short_repr
from .errors import (
    OperatingPointError,
    SpeedProfileError,
    check_numbers,
    check_option,
    plain,
    read_toml,
)
from .plant import SPEED_RANGE, check_below_critical, check_speed, critical_speeds
from .roads import MAX_ROAD_LENGTH, Road
from .vehicle import Vehicle

__all__ = ["INTERPOLATIONS", "LONGITUDINAL_LIMITS", "SpeedProfile", "constant", "limit",
           "table"]

#: Interpolations between the knots of a profile.
INTERPOLATIONS = ("linear", "constant-acceleration")
# A profile that covers a road may end short of it by this relative rounding.
_COVER_RTOL = 1e-9


def _knots(values, name: str, unit: str) -> np.ndarray:
    arr = check_numbers(name, values, unit, SpeedProfileError)
    if arr.ndim != 1 or arr.size < 2:
        raise SpeedProfileError(
            f"{name} must be a list of at least 2 numbers in {unit}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise SpeedProfileError(f"{name} must be finite {unit}, got {values!r}")
    return arr


@dataclasses.dataclass(frozen=True, eq=False)
class SpeedProfile:
    r"""Forward speed :math:`v_x(s)` along a road.

    Parameters
    ----------
    s : array_like
        Knots [m]: strictly increasing, from ``s[0] = 0``, at least two.
    v_x : array_like
        Speed at each knot [m/s], within :data:`lazyveh_ctrl.plant.SPEED_RANGE`.
    interpolation : {'linear', 'constant-acceleration'}
        :math:`v_x` or :math:`v_x^2` linear in :math:`s` between knots.
    name : str
        Label.

    Raises
    ------
    SpeedProfileError
        Knots not finite, not increasing, not from 0, or of different
        lengths.
    OperatingPointError
        A speed that is not finite or outside the speed range.
    OptionError
        An unknown interpolation.
    """

    s: np.ndarray
    v_x: np.ndarray
    interpolation: str = "linear"
    name: str = ""

    def __post_init__(self):
        s = _knots(self.s, "s", "m")
        v = _knots(self.v_x, "v_x", "m/s")
        if s.size != v.size:
            raise SpeedProfileError(
                f"s and v_x must have the same number of knots, got {s.size} and {v.size}")
        if s[0] != 0.0:
            raise SpeedProfileError(f"s must start at 0 m (the road start), got {plain(s[0])} m")
        if np.any(np.diff(s) <= 0):
            i = int(np.argmax(np.diff(s) <= 0))
            raise SpeedProfileError(
                f"s must be strictly increasing, got s[{i}] = {plain(s[i])} m and "
                f"s[{i + 1}] = {plain(s[i + 1])} m")
        check_speed(v, "v_x")
        check_option("interpolation", self.interpolation, INTERPOLATIONS)
        if not isinstance(self.name, str):
            raise SpeedProfileError(f"name must be a string, got {self.name!r}")
        for array in (s, v):
            array.setflags(write=False)
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "v_x", v)

    # -- evaluation ----------------------------------------------------------
    @property
    def length(self) -> float:
        """Arc length covered [m] (the last knot)."""
        return float(self.s[-1])

    def _piece(self, s):
        s = np.asarray(s, dtype=float)
        if np.any(~np.isfinite(s)) or np.any(s < 0) or np.any(s > self.length * (1 + 1e-12)):
            bad = s[~(np.isfinite(s) & (s >= 0) & (s <= self.length * (1 + 1e-12)))]
            raise SpeedProfileError(
                f"s must be within the profile, 0 to {self.length:.6g} m, got {bad.flat[0]!r} m")
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, self.s.size - 2)
        return s, i

    def __call__(self, s) -> np.ndarray:
        """Speed :math:`v_x(s)` [m/s] at arc lengths ``s`` [m] within the profile."""
        s, i = self._piece(s)
        s0, s1, v0, v1 = self.s[i], self.s[i + 1], self.v_x[i], self.v_x[i + 1]
        w = (s - s0) / (s1 - s0)
        if self.interpolation == "linear":
            return v0 + w * (v1 - v0)
        return np.sqrt(v0**2 + w * (v1**2 - v0**2))

    def acceleration(self, s) -> np.ndarray:
        r"""Longitudinal acceleration :math:`a_x = v_x\,dv_x/ds` [m/s^2] at ``s`` [m].

        On a knot, the value of the piece that starts there.
        """
        s, i = self._piece(s)
        ds = self.s[i + 1] - self.s[i]
        if self.interpolation == "linear":
            return self(s) * (self.v_x[i + 1] - self.v_x[i]) / ds
        return (self.v_x[i + 1] ** 2 - self.v_x[i] ** 2) / (2 * ds)

    def kinks(self, min_jump: float = 0.0) -> np.ndarray:
        r"""Interior knots [m] where :math:`a_x` jumps by more than ``min_jump`` [m/s^2].

        :math:`v_x(s)` is continuous at every knot; its derivative, and so
        :math:`a_x = v_x\,dv_x/ds`, may jump there. A solver that puts these
        knots on its grid integrates smooth pieces.
        """
        ds = np.diff(self.s)
        if self.interpolation == "linear":
            slope = np.diff(self.v_x) / ds
            jump = self.v_x[1:-1] * np.diff(slope)
        else:
            jump = np.diff(np.diff(self.v_x**2) / (2 * ds))
        return self.s[1:-1][np.abs(jump) > min_jump]

    def _piece_times(self) -> np.ndarray:
        """Travel time of each piece [s] (exact for either interpolation)."""
        ds = np.diff(self.s)
        v0, v1 = self.v_x[:-1], self.v_x[1:]
        if self.interpolation == "constant-acceleration":
            return 2 * ds / (v0 + v1)
        # v linear in s: ds/dt = v gives t = ds ln(v1/v0)/(v1 - v0), ds/v at equal speeds.
        same = np.isclose(v0, v1, rtol=1e-12, atol=0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            varying = ds * np.log(v1 / v0) / (v1 - v0)
        return np.where(same, 2 * ds / (v0 + v1), varying)

    def time(self, s) -> np.ndarray:
        """Time [s] at which the reference point, moving at the profile speed, reaches ``s``."""
        s, i = self._piece(s)
        t0 = np.concatenate([[0.0], np.cumsum(self._piece_times())])[i]
        v0, v = self.v_x[i], self(s)
        d = s - self.s[i]
        if self.interpolation == "constant-acceleration":
            return t0 + 2 * d / (v0 + v)
        same = np.isclose(v0, v, rtol=1e-12, atol=0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            varying = d * np.log(v / v0) / (v - v0)
        return t0 + np.where(same, 2 * d / (v0 + v), varying)

    def arc_length(self, t) -> np.ndarray:
        r"""Arc length [m] of the reference point at times ``t`` [s]: ``ds/dt = v_x(s)``.

        Parameters
        ----------
        t : array_like
            Times [s] from 0 to :meth:`time` ``(self.length)``.

        Notes
        -----
        Exact on each piece: :math:`s = s_i + v_i\tau + a_i\tau^2/2` for
        constant acceleration, :math:`s = s_i + (v_i/k)(e^{k\tau} - 1)` for
        :math:`v_x` linear in :math:`s` with slope :math:`k`.
        """
        t = np.asarray(t, dtype=float)
        knots_t = np.concatenate([[0.0], np.cumsum(self._piece_times())])
        if np.any(~np.isfinite(t)) or np.any(t < 0) or np.any(t > knots_t[-1] * (1 + 1e-12)):
            raise SpeedProfileError(
                f"t must be within the profile, 0 to {knots_t[-1]:.6g} s, got {t!r}")
        i = np.clip(np.searchsorted(knots_t, t, side="right") - 1, 0, self.s.size - 2)
        tau = t - knots_t[i]
        s0, v0 = self.s[i], self.v_x[i]
        ds = self.s[i + 1] - s0
        if self.interpolation == "constant-acceleration":
            a = (self.v_x[i + 1] ** 2 - v0**2) / (2 * ds)
            out = s0 + v0 * tau + 0.5 * a * tau**2
        else:
            k = (self.v_x[i + 1] - v0) / ds
            small = np.abs(k * tau) < 1e-8
            with np.errstate(divide="ignore", invalid="ignore"):
                grow = v0 * np.expm1(k * tau) / k
            out = s0 + np.where(small, v0 * tau * (1 + 0.5 * k * tau), grow)
        return np.minimum(out, self.s[i + 1])

    # -- checks --------------------------------------------------------------
    def check_covers(self, road: Road) -> None:
        """Raise :class:`SpeedProfileError` if the profile ends before the road does."""
        if self.length < road.length * (1 - _COVER_RTOL):
            raise SpeedProfileError(
                f"the speed profile {self.name or '(unnamed)'} covers {self.length:.6g} m, "
                f"shorter than the road {road.name or '(unnamed)'} ({road.length:.6g} m)")

    def check_below_critical(self, vehicle: Vehicle) -> None:
        """A :class:`~lazyveh_ctrl.errors.CriticalSpeedError` where v_x reaches v_c of the car."""
        check_below_critical(np.max(self.v_x), critical_speeds(vehicle.params),
                             name=f"the speed profile {self.name or '(unnamed)'}'s v_x",
                             who=f"vehicle {vehicle.name or '(unnamed)'}")

    # -- files -------------------------------------------------------------------
    @classmethod
    def from_toml(cls, path) -> SpeedProfile:
        """Read a profile file: a ``[profile]`` table with ``s`` [m] and ``v_x`` [m/s] lists.

        Optional keys: ``name`` and ``interpolation`` (default ``"linear"``).

        Raises
        ------
        SpeedProfileError
            An unreadable file, invalid TOML, unknown or missing keys, or bad
            knots; the message names the file.
        """
        path = Path(path)
        data = read_toml(path, "speed profile file", SpeedProfileError)
        table_ = data.get("profile")
        if not isinstance(table_, dict) or set(data) != {"profile"}:
            raise SpeedProfileError(f"{path}: needs exactly one [profile] table, got keys "
                                    f"{sorted(data)}")
        unknown = set(table_) - {"s", "v_x", "name", "interpolation"}
        if unknown:
            raise SpeedProfileError(f"{path}: unknown key(s) {sorted(unknown)} in [profile]; "
                                    "allowed: s, v_x, name, interpolation")
        missing = [k for k in ("s", "v_x") if k not in table_]
        if missing:
            raise SpeedProfileError(f"{path}: missing key(s) {missing} in [profile]")
        try:
            return cls(table_["s"], table_["v_x"], table_.get("interpolation", "linear"),
                       table_.get("name", path.stem))
        except (SpeedProfileError, OperatingPointError) as exc:
            raise type(exc)(f"{path}: {exc}") from None

    def to_dict(self) -> dict:
        """The knots and settings as plain lists (SI units)."""
        return {"name": self.name, "interpolation": self.interpolation,
                "s": self.s.tolist(), "v_x": self.v_x.tolist()}

    def __repr__(self) -> str:
        return short_repr(self, "name", "interpolation", "s", "v_x")


def constant(v_x: float, length: float = MAX_ROAD_LENGTH) -> SpeedProfile:
    """A constant speed [m/s] over ``length`` [m] (default: any road).

    Examples
    --------
    >>> float(constant(20.0)(123.0))
    20.0
    """
    v = check_speed(v_x, single=True)
    return SpeedProfile([0.0, float(length)], [v, v], name=f"constant {v:g} m/s")


def table(s, v_x, *, name: str = "") -> SpeedProfile:
    """A table of ``(s, v_x)`` knots [m, m/s], linear in ``s`` between them."""
    return SpeedProfile(s, v_x, "linear", name)


def _limit(name: str, value, unit: str, sign: int = 1) -> float:
    """A finite number of the given sign, or :class:`SpeedProfileError`."""
    if isinstance(value, bool | str | bytes) or value is None:
        raise SpeedProfileError(f"{name} must be a number in {unit}, got {value!r}",
                                argument=name)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SpeedProfileError(f"{name} must be a number in {unit}, got {value!r}",
                                argument=name) from None
    if not (math.isfinite(v) and v * sign > 0):
        allowed = "> 0" if sign > 0 else "< 0"
        raise SpeedProfileError(f"{name} must be finite and {allowed} {unit}, got {value!r}",
                                argument=name)
    return v


def _banked_room(road: Road, s: np.ndarray, a_y_max: float) -> np.ndarray:
    """``a_y_max - g sin(phi) sign(kappa)`` at the knots, the least of each and its neighbours."""
    from .core.model import GRAVITY

    lean = GRAVITY * np.sin(np.asarray(road.roll(s), dtype=float))
    bad = np.abs(lean) > a_y_max
    if bad.any():
        i = int(np.argmax(bad))
        raise SpeedProfileError(
            f"a_y_max = {a_y_max:g} m/s^2 is below the road's own g sin(phi) = "
            f"{abs(float(lean[i])):.4g} m/s^2 at s = {s[i]:.6g} m (bank "
            f"{float(road.roll(s[i])):.4g} rad): a car slow enough would slide down it",
            argument="a_y_max")
    sign = np.sign(np.asarray(road.curvature(s), dtype=float))
    room = np.where(sign != 0.0, a_y_max - lean * sign, a_y_max - np.abs(lean))
    return np.minimum(room, np.minimum(np.append(room[1:], np.inf), np.append(np.inf, room[:-1])))


def limit(vehicle: Vehicle, road: Road, *, a_y_max: float, a_x_min: float, a_x_max: float,
          v_x_max: float, ds: float | None = None) -> SpeedProfile:
    r"""The fastest profile within lateral and longitudinal acceleration limits.

    Parameters
    ----------
    vehicle : Vehicle
        The car (an oversteer car's ``v_x_max`` must stay below its critical speed).
    road : Road
        The road; its exact curvature :math:`\kappa(s)` sets the lateral limit.
    a_y_max : float
        Largest :math:`|a_y| = v_x^2|\kappa(s)|` [m/s^2], > 0 (on a banked road
        :math:`|v_x^2\kappa + g\sin\phi|`, relative to the road plane).
    a_x_min, a_x_max : float
        Braking (< 0) and driving (> 0) limits of :math:`a_x` [m/s^2].
    v_x_max : float
        Top speed [m/s].
    ds : float, optional
        Knot spacing [m]; default 0.5 m (at most 1/2000 of the road), plus
        both sides of every join.

    Returns
    -------
    SpeedProfile
        ``constant-acceleration`` interpolation: :math:`a_x` is constant on
        every piece and within the limits exactly, and :math:`|a_y| \le`
        ``a_y_max`` everywhere (not only at the knots).

    Raises
    ------
    SpeedProfileError
        A limit of the wrong sign, not finite, or a ``v_x_max`` at or above the
        critical speed.

    Notes
    -----
    The classic forward-backward pass: :math:`v_i \le \min(v_{max},
    \sqrt{a_{y,max}/\bar\kappa_i})` with :math:`\bar\kappa_i` the largest
    :math:`|\kappa|` of the two pieces that meet at knot :math:`i` (on a piece
    both :math:`v^2` and :math:`|\kappa|` are linear in :math:`s`, so
    :math:`v^2|\kappa| \le \max(v_i^2, v_{i+1}^2)\bar\kappa \le a_{y,max}`;
    the cost is the curvature change over one piece, below 1 % of the speed
    at the default spacing). On a banked road (:class:`lazyveh_ctrl.roads.Bank`)
    :math:`|a_y| = |v^2\kappa + g\sin\phi|`, relative to the road plane:
    :math:`a_{y,max}` becomes :math:`a_{y,max} - g\sin\phi\,\mathrm{sign}\,\kappa`
    (more room where the bank leans into the curve), the smallest of the
    knot's and its neighbours'; a bank whose :math:`g|\sin\phi|` alone passes
    :math:`a_{y,max}` is refused (a slow car would slide down it); forward,
    :math:`v_{i+1}^2 \le v_i^2 + 2 a_{x,max}\Delta s`; backward,
    :math:`v_i^2 \le v_{i+1}^2 - 2 a_{x,min}\Delta s`. At a curvature jump the
    larger curvature of the two sides limits the join.
    """
    a_y_max = _limit("a_y_max", a_y_max, "m/s^2")
    a_x_max = _limit("a_x_max", a_x_max, "m/s^2")
    brake = -_limit("a_x_min", a_x_min, "m/s^2", sign=-1)
    try:
        v_top = check_speed(v_x_max, "v_x_max", single=True)
    except OperatingPointError as exc:
        raise SpeedProfileError(str(exc), argument=exc.argument) from None
    check_below_critical(v_top, critical_speeds(vehicle.params), name="v_x_max",
                         who=f"vehicle {vehicle.name or '(unnamed)'}",
                         why="for the laws to have a steady state")
    if ds is None:
        ds = min(0.5, road.length / 2000)
    ds = _limit("ds", ds, "m")
    road.check_sampling(ds, "the limit speed profile")  # the memory rule, first
    n = int(math.ceil(road.length / ds))
    s = np.union1d(np.linspace(0.0, road.length, n + 1), road.joins)
    kappa = np.abs(road.evaluate(s).kappa)
    if road.joins.size:  # both sides of each join
        lo = np.abs(road.evaluate(np.maximum(road.joins - 1e-9, 0.0)).kappa)
        at = np.searchsorted(s, road.joins)
        kappa[at] = np.maximum(kappa[at], lo)
    # the largest |kappa| of the two pieces that meet at a knot: |kappa| is linear on a
    # piece and v^2 too, so v_i^2 max|kappa| <= a_y_max bounds v^2 |kappa| on the whole piece
    kappa = np.maximum(kappa, np.maximum(np.append(kappa[1:], 0.0), np.append(0.0, kappa[:-1])))
    room = a_y_max
    if road.banked:
        room = _banked_room(road, s, a_y_max)
    with np.errstate(divide="ignore"):
        v_lat = np.sqrt(room / kappa)
    v = np.minimum(v_top, v_lat)
    low = SPEED_RANGE[0]
    if np.any(v < low):
        i = int(np.argmax(v < low))
        raise SpeedProfileError(
            f"a_y_max = {a_y_max:g} m/s^2 allows only {v[i]:.3g} m/s at s = {s[i]:.6g} m "
            f"(curvature {kappa[i]:.6g} 1/m), below the lowest speed {low:g} m/s",
            argument="a_y_max")
    step = np.diff(s)
    v2 = v**2
    for i in range(s.size - 1):                      # forward: driving limit
        v2[i + 1] = min(v2[i + 1], v2[i] + 2 * a_x_max * step[i])
    for i in range(s.size - 2, -1, -1):              # backward: braking limit
        v2[i] = min(v2[i], v2[i + 1] + 2 * brake * step[i])
    return SpeedProfile(s, np.sqrt(v2), "constant-acceleration",
                        name=f"limit a_y {a_y_max:g}, a_x [{-brake:g}, {a_x_max:g}], "
                             f"v_x_max {v_top:g}")
