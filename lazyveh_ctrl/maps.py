"""Steady-state surface maps, the ICR map and its inverse (Sect. 1.3.1-1.3.2).

``steady_state_map`` evaluates the steady-state responses ``S * delta`` on a
(v_x, delta) grid (Figs. 1.13-1.15); ``icr_map`` gives the body-frame ICR on
such a grid (eqs. 1.78-1.79, Fig. 1.17); ``tangent_point_curve`` the tangent
point against speed (Fig. 1.18); and ``inverse_icr`` the (v_x, delta) that put
the steady-state ICR at a wanted point, in closed form.

Grids: when ``v_x`` and ``delta`` are both 1-D they span a grid
``np.meshgrid(v_x, delta, indexing="ij")`` (axis 0 is speed, axis 1 steer);
otherwise they are broadcast against each other as they are.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .core import kinematics
from .core.conventions import DELTA_MAX, ICR_V_X_RANGE, LIMIT_RTOL, OUTPUTS
from .core.model import LINEAR_TIRE_A_Y
from .core.reprs import short_repr
from .errors import (
    InfeasibleICRError,
    OperatingPointError,
    check_numbers,
    check_option,
    check_positive,
)
from .plant import (
    below_critical,
    check_speed,
    critical_speeds,
    handling,
    near_critical,
    steady_state_gains,
)
from .vehicle import Vehicle

__all__ = [
    "ICR_V_X_RANGE",
    "ICRInverse",
    "ICRMap",
    "SteadyStateMap",
    "TangentPointCurve",
    "icr_map",
    "inverse_icr",
    "steady_state_map",
    "tangent_point_curve",
]



@dataclasses.dataclass(frozen=True)
class SteadyStateMap:
    """Steady-state surfaces on a (v_x, delta) grid (see :func:`steady_state_map`).

    Attributes
    ----------
    vehicle : Vehicle
        The car.
    V, DELTA : ndarray
        Speed [m/s] and steer angle [rad] at each grid point.
    v_y, r, beta, a_y, kappa : ndarray
        Steady-state lateral velocity [m/s], yaw rate [rad/s], side-slip
        [rad], lateral acceleration [m/s^2] and curvature [1/m].
    """

    vehicle: Vehicle
    V: np.ndarray
    DELTA: np.ndarray
    v_y: np.ndarray
    r: np.ndarray
    beta: np.ndarray
    a_y: np.ndarray
    kappa: np.ndarray

    def surface(self, output: str) -> np.ndarray:
        """Return the surface of one output by name (``'v_y', 'r', 'beta', 'a_y', 'kappa'``)."""
        check_option("output", output, OUTPUTS)
        return getattr(self, output)

    def __repr__(self) -> str:
        return short_repr(self, "vehicle", "V", "DELTA", "a_y", "kappa")


@dataclasses.dataclass(frozen=True)
class ICRMap:
    """Steady-state body-frame ICR on a (v_x, delta) grid (see :func:`icr_map`).

    Attributes
    ----------
    vehicle : Vehicle
        The car.
    V, DELTA : ndarray
        Speed [m/s] and steer angle [rad] at each grid point.
    x_0, y_0 : ndarray
        Body-frame ICR [m], eqs. (1.78)-(1.79).
    beta, kappa : ndarray
        Steady-state side-slip [rad] and curvature [1/m].
    """

    vehicle: Vehicle
    V: np.ndarray
    DELTA: np.ndarray
    x_0: np.ndarray
    y_0: np.ndarray
    beta: np.ndarray
    kappa: np.ndarray

    def __repr__(self) -> str:
        return short_repr(self, "vehicle", "V", "DELTA", "x_0", "y_0")

    def plot(self, ax=None, **kw):
        """Draw the ICR map (:func:`lazyveh_ctrl.plotting.plot_icr_map`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes or array of Axes, optional
            Axes to draw in; default a new figure.
        **kw
            Passed to :func:`~lazyveh_ctrl.plotting.plot_icr_map` (``paths``).

        Returns
        -------
        lazyveh_ctrl.plotting.base.PlotResult
            A ``ct.ControlPlot``.
        """
        from .plotting.maps import plot_icr_map  # matplotlib only when drawing

        return plot_icr_map(self, ax=ax, **kw)


@dataclasses.dataclass(frozen=True)
class TangentPointCurve:
    """Tangent point against speed (see :func:`tangent_point_curve`).

    Attributes
    ----------
    vehicle : Vehicle
        The car.
    v_x : ndarray
        Speeds [m/s].
    x_0 : ndarray
        Body x coordinate of the tangent point [m] at each speed.
    tangent_speed : float or None
        Speed where the tangent point is at the mass centre (beta = 0) [m/s].
    rear_axle, front_axle : float
        Body x of the axles, ``-a2`` and ``a1`` [m].
    """

    vehicle: Vehicle
    v_x: np.ndarray
    x_0: np.ndarray
    tangent_speed: float | None
    rear_axle: float
    front_axle: float

    def __repr__(self) -> str:
        return short_repr(self, "vehicle", "v_x", "x_0", "tangent_speed")

    def plot(self, ax=None, **kw):
        """Draw the tangent point against speed (:func:`lazyveh_ctrl.plotting.plot_tangent_point`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes or array of Axes, optional
            Axes to draw in; default a new figure.
        **kw
            Passed to :func:`~lazyveh_ctrl.plotting.plot_tangent_point`.

        Returns
        -------
        lazyveh_ctrl.plotting.base.PlotResult
            A ``ct.ControlPlot``.
        """
        from .plotting.maps import plot_tangent_point  # matplotlib only when drawing

        return plot_tangent_point(self.vehicle, self.v_x, ax=ax, **kw)


@dataclasses.dataclass(frozen=True)
class ICRInverse:
    """Inputs that give a wanted steady-state ICR (see :func:`inverse_icr`).

    Attributes
    ----------
    v_x : float or ndarray
        Forward speed [m/s].
    delta : float or ndarray
        Steer angle [rad].
    a_y : float or ndarray
        Steady-state lateral acceleration ``v_x**2 * kappa`` [m/s^2].
    beta : float or ndarray
        Steady-state side-slip [rad].
    kappa : float or ndarray
        Steady-state curvature [1/m].
    """

    v_x: float | np.ndarray
    delta: float | np.ndarray
    a_y: float | np.ndarray
    beta: float | np.ndarray
    kappa: float | np.ndarray

    def __repr__(self) -> str:
        return short_repr(self, "v_x", "delta", "a_y", "beta", "kappa")


def _steers(delta) -> np.ndarray:
    """Steer angles [rad]: numbers (:func:`~lazyveh_ctrl.errors.check_numbers`), finite."""
    d = check_numbers("delta", delta, "rad")
    if not np.all(np.isfinite(d)):
        bad = d[~np.isfinite(d)].flat[0] if d.ndim else float(d)
        raise OperatingPointError(f"delta must be finite rad, got {float(bad)!r}",
                                  argument="delta")
    return d


def _grid(v_x, delta) -> tuple[np.ndarray, np.ndarray]:
    v = check_speed(v_x)
    d = _steers(delta)
    if v.ndim == 1 and d.ndim == 1:
        return np.meshgrid(v, d, indexing="ij")
    try:
        return np.broadcast_arrays(v, d)
    except ValueError:
        raise OperatingPointError(
            f"v_x and delta must be 1-D grids or broadcastable arrays, got shapes "
            f"{v.shape} and {d.shape}") from None


def steady_state_map(vehicle: Vehicle, v_x, delta) -> SteadyStateMap:
    r"""Steady-state surface maps of v_y, r, beta, a_y and kappa (Figs. 1.13-1.15).

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float or array_like
        Forward speed(s) [m/s], finite, > 0 and below any critical speed.
    delta : float or array_like
        Steer angle(s) [rad], finite. Two 1-D arrays span a grid (axis 0
        speed, axis 1 steer); otherwise ``v_x`` and ``delta`` are broadcast.

    Returns
    -------
    SteadyStateMap
        The grids ``V, DELTA`` and each surface, e.g. ``a_y = S_a(V) * DELTA``.

    Raises
    ------
    OperatingPointError
        On a speed that is not finite and > 0, or a non-finite steer angle.
    CriticalSpeedError
        At or above the critical speed.

    Notes
    -----
    Each surface is the steady-state response times the steer angle,
    :math:`(q)_{ss} = S_q(v_x)\,\delta`, with the gains of eqs. (1.21)-(1.24)
    and (1.40).

    Examples
    --------
    >>> car = Vehicle.from_preset("chapter")
    >>> m = steady_state_map(car, [10.0, 20.0], np.radians([1.0, 2.0, 3.0]))
    >>> m.a_y.shape
    (2, 3)
    >>> round(float(m.a_y[1, 2]), 2)  # S_a(20) * 3 deg, eq. (1.65)
    5.46
    """
    V, DELTA = _grid(v_x, delta)
    gains = steady_state_gains(vehicle, V) * DELTA[..., None]
    surfaces = {name: gains[..., i] for i, name in enumerate(OUTPUTS)}
    return SteadyStateMap(vehicle=vehicle, V=V, DELTA=DELTA, **surfaces)


def icr_map(vehicle: Vehicle, v_x, delta) -> ICRMap:
    r"""Body-frame ICR map: steady-state ICR on a (v_x, delta) grid (Fig. 1.17).

    Row ``i`` of a 1-D x 1-D grid is the constant-speed line ``v_x[i]`` over
    steer; column ``j`` is the constant-steer line ``delta[j]`` over speed.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float or array_like
        Forward speed(s) [m/s], finite, > 0 and below any critical speed.
    delta : float or array_like
        Steer angle(s) [rad], finite and nonzero.

    Returns
    -------
    ICRMap
        ``V, DELTA, x_0, y_0, beta, kappa``.

    Raises
    ------
    OperatingPointError
        On a bad speed, a non-finite steer angle, or ``delta == 0`` (straight
        driving: the ICR is at infinity).
    CriticalSpeedError
        At or above the critical speed.

    Notes
    -----
    Eqs. (1.78)-(1.79):

    .. math::

        x_0 = -\frac{\sin(\delta S_\beta)}{\delta S_\kappa},\qquad
        y_0 = \frac{\cos(\delta S_\beta)}{\delta S_\kappa}

    Examples
    --------
    >>> car = Vehicle.from_preset("chapter")
    >>> m = icr_map(car, [5.0, 15.0], np.radians([1.0, 2.0]))
    >>> bool(np.all(np.abs(m.x_0[1]) < 1e-12))  # tangent speed: ICR abeam the CG
    True
    """
    V, DELTA = _grid(v_x, delta)
    if np.any(DELTA == 0):
        raise OperatingPointError(
            "delta must be nonzero rad for an ICR map, got 0.0: straight driving has "
            "kappa = 0 and the ICR at infinity (R = 1/kappa)")
    gains = steady_state_gains(vehicle, V)
    s_beta, s_kappa = gains[..., 2], gains[..., 4]
    x_0, y_0 = kinematics.steady_state_icr(DELTA, s_beta, s_kappa)
    return ICRMap(vehicle=vehicle, V=V, DELTA=DELTA, x_0=x_0, y_0=y_0,
                  beta=s_beta * DELTA, kappa=s_kappa * DELTA)


def tangent_point_curve(vehicle: Vehicle, v_x, delta=None) -> TangentPointCurve:
    r"""Tangent point x_0 against speed (Fig. 1.18).

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : array_like
        Speeds [m/s], finite, > 0 and below any critical speed.
    delta : float or array_like, optional
        Steer angle [rad]; without it the small-steer limit
        :math:`-S_\beta/S_\kappa`.

    Returns
    -------
    TangentPointCurve
        Speeds, tangent-point x_0 [m], tangent speed and axle positions.

    Notes
    -----
    The tangent point :math:`B(x_0, 0)` is the body point whose velocity is
    tangent to the path (Sect. 1.3.2), with :math:`x_0` of eq. (1.78). It is
    on the rear axle (:math:`-a_2`) as :math:`v_x \to 0` and at the mass
    centre at the tangent speed.

    Examples
    --------
    >>> c = tangent_point_curve(Vehicle.from_preset("chapter"), [1e-3, 15.0])
    >>> np.round(c.x_0, 6), c.tangent_speed
    (array([-1.5,  0. ]), 15.0)
    """
    v = np.atleast_1d(check_speed(v_x))
    if delta is not None:
        delta = _steers(delta)
    h = handling(vehicle)
    return TangentPointCurve(vehicle=vehicle, v_x=v, x_0=np.asarray(h.tangent_point(v, delta)),
                             tangent_speed=h.tangent_speed, rear_axle=-vehicle.a2,
                             front_axle=vehicle.a1)


def _fail(mask: np.ndarray, reason: str, *, v_c: float | None = None, mentions=(),
          **values) -> None:
    """InfeasibleICRError for the first point of ``mask``: its values and the reason.

    With ``v_c``, a point whose speed is in the near-critical band
    (:func:`lazyveh_ctrl.plant.near_critical`) is said to be at the critical
    speed: there the steer needed for any curvature goes to zero, whatever
    other limit the point fails.
    """
    if not np.any(mask):
        return
    index = tuple(int(i[0]) for i in np.nonzero(mask)) if mask.ndim else ()
    at = f" at index {index}" if index else ""
    shown = ", ".join(f"{k} = {float(np.asarray(v)[index]):.6g}" for k, v in values.items())
    if v_c is not None:
        v = float(np.asarray(values["v_x"])[index])
        if near_critical(v, v_c):
            reason += (f"; v_x is (within 2 %) at the critical speed {v_c:.6g} m/s, below "
                       f"it by a relative {1 - v / v_c:.2g}")
    raise InfeasibleICRError(f"no steady state gives the ICR{at} ({shown}): {reason}",
                             mentions=mentions)


def _speed_range(v_x_range) -> tuple[float, float]:
    """``v_x_range`` as (low, high) [m/s]: two speeds of :func:`check_speed`, low < high."""
    try:
        shape = () if isinstance(v_x_range, str | bytes) else np.shape(v_x_range)
    except ValueError:  # a ragged sequence
        shape = ()
    if shape != (2,):
        raise OperatingPointError(
            f"v_x_range must be a pair (low, high) of speeds in m/s, got {v_x_range!r}",
            argument="v_x_range")
    low, high = (float(v) for v in check_speed(v_x_range, "v_x_range"))
    if not low < high:
        raise OperatingPointError(
            f"v_x_range must be (low, high) m/s with low < high, got {v_x_range!r}",
            argument="v_x_range")
    return low, high


def inverse_icr(vehicle: Vehicle, x_0, y_0, *, v_x_range: tuple[float, float] = ICR_V_X_RANGE,
                a_y_max: float | None = LINEAR_TIRE_A_Y, delta_max: float | None = DELTA_MAX
                ) -> ICRInverse:
    r"""Speed and steer angle that put the steady-state ICR at (x_0, y_0).

    The inverse of :func:`icr_map`, in closed form and vectorised.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    x_0, y_0 : float or array_like
        Wanted body-frame ICR [m], broadcast together; ``y_0 > 0`` is a left
        turn, ``y_0 < 0`` a right turn.
    v_x_range : (float, float)
        Allowed forward speeds, inclusive [m/s]: two speeds within
        :data:`lazyveh_ctrl.plant.SPEED_RANGE`, low < high.
    a_y_max : float or None
        Largest allowed steady-state :math:`|a_y|` [m/s^2], finite and > 0;
        default 0.5 g, the chapter's limit of the linear model (Sect. 1.3).
        None: no limit.
    delta_max : float or None
        Largest allowed :math:`|\delta|` [rad], finite and > 0; default 30
        deg, a road-car steer lock (not from the chapter). None: no limit.

    Returns
    -------
    ICRInverse
        ``v_x, delta, a_y, beta, kappa``, floats for scalar input.

    Raises
    ------
    InfeasibleICRError
        If the point is not finite, has ``y_0 == 0``, needs no real forward
        speed (tangent point behind the rear axle), a speed outside
        ``v_x_range`` or at or above the critical speed, or exceeds
        ``a_y_max`` or ``delta_max``. The message gives the reason and the
        values of the first such point; one that fails a limit within 2 %
        of the critical speed (:func:`lazyveh_ctrl.plant.near_critical`) is
        also said to be at the critical speed.
    OperatingPointError
        On bad limits, naming the argument, its unit and the value:
        ``v_x_range`` not a pair of speeds (:func:`lazyveh_ctrl.plant.check_speed`)
        with low < high; ``a_y_max`` or ``delta_max`` not a finite number > 0
        (:func:`lazyveh_ctrl.errors.check_positive`; strings are refused).

    Notes
    -----
    Inverting (1.41)-(1.42) on the branch :math:`|\beta| < \pi/2` gives
    :math:`\beta = \operatorname{atan2}(-x_0\,\mathrm{sgn}\,y_0, |y_0|)` and
    :math:`\kappa = \cos\beta / y_0`. In steady state :math:`\beta = \delta
    S_\beta` and :math:`\kappa = \delta S_\kappa` (eqs. 1.78-1.79), so

    .. math::

        \frac{\beta}{\kappa} = \frac{S_\beta}{S_\kappa}
        = a_2 - \frac{m a_1}{l C_{\alpha 2}} v_x^2

    (:func:`lazyveh_ctrl.core.kinematics.sideslip_curvature_ratio`), linear in
    :math:`v_x^2`: there is at most one forward speed, so the solution is
    unique. Then :math:`\delta = \kappa / S_\kappa(v_x)`. For the chapter's
    car :math:`v_x^2 = 225 - 150\,\beta/\kappa`.

    Examples
    --------
    >>> car = Vehicle.from_preset("chapter")
    >>> m = icr_map(car, 20.0, np.radians(2.0))
    >>> sol = inverse_icr(car, m.x_0, m.y_0)
    >>> round(sol.v_x, 9), round(float(np.degrees(sol.delta)), 9)
    (20.0, 2.0)
    """
    low, high = _speed_range(v_x_range)
    if a_y_max is not None:
        a_y_max = check_positive("a_y_max", a_y_max, "m/s^2")
    if delta_max is not None:
        delta_max = check_positive("delta_max", delta_max, "rad")
    x, y = check_numbers("x_0", x_0, "m"), check_numbers("y_0", y_0, "m")
    try:
        x, y = np.broadcast_arrays(x, y)
    except ValueError:
        raise OperatingPointError(f"x_0 of shape {x.shape} and y_0 of shape {y.shape} [m] must "
                                  "broadcast to one shape", argument="x_0") from None
    _fail(~(np.isfinite(x) & np.isfinite(y)), "x_0 and y_0 must be finite m", x_0=x, y_0=y)
    _fail(y == 0, "y_0 = 0 needs |beta| = 90 deg (or R = 0)", x_0=x, y_0=y)
    beta, kappa = kinematics.sideslip_curvature(x, y)
    v2 = kinematics.speed_squared_from_ratio(vehicle.params, beta / kappa)
    _fail(v2 <= 0, f"no real forward speed: the tangent point would be behind the rear "
          f"axle x = -a2 = {-vehicle.a2:g} m", x_0=x, y_0=y, **{"v_x^2": v2})
    v = np.sqrt(v2)
    _fail((v < low) | (v > high), f"speed outside v_x_range = [{low:g}, {high:g}] m/s",
          mentions=("v_x_range",), x_0=x, y_0=y, v_x=v)
    v_c = float(critical_speeds(vehicle.params))
    _fail(~below_critical(v, v_c),
          f"speed at or above the critical speed {v_c:.6g} m/s", x_0=x, y_0=y, v_x=v)
    a_y = v2 * kappa
    if a_y_max is not None:
        _fail(np.abs(a_y) > a_y_max * (1 + LIMIT_RTOL),
              f"|a_y| above a_y_max = {a_y_max:g} m/s^2", v_c=v_c, mentions=("a_y_max",),
              x_0=x, y_0=y, v_x=v, a_y=a_y)
    delta = kappa / steady_state_gains(vehicle, v, "kappa")
    if delta_max is not None:
        _fail(np.abs(delta) > delta_max * (1 + LIMIT_RTOL),
              f"|delta| above delta_max = {delta_max:g} rad",
              v_c=v_c, mentions=("delta_max",), x_0=x, y_0=y, v_x=v, delta=delta)
    out = {"v_x": v, "delta": delta, "a_y": a_y, "beta": beta, "kappa": kappa}
    if x.ndim == 0:
        out = {name: float(value) for name, value in out.items()}
    return ICRInverse(**out)
