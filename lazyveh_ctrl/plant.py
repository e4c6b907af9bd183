"""The lateral plant as python-control systems, steady state and handling.

``lateral_plant`` is the linear bicycle model of eq. (1.14) at one speed as a
:class:`control.StateSpace` with named signals; :class:`LateralPlantFamily`
is the speed-dependent (LPV) family over a speed grid; ``steady_state_gains``
is the closed-form DC gain derived in :mod:`lazyveh_ctrl.symbolic`; and
``handling`` characterises the steer behaviour, with the critical speed
found on the pole locus.

The closed forms come from :mod:`lazyveh_ctrl.core.derived`, the numpy
module generated from the sympy derivation, so no call here imports sympy.
python-control is imported only by the functions that return its systems:
steady-state gains and handling need numpy alone.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import functools
import math
import warnings
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING

import numpy as np

from .core import derived, kinematics
from .core.conventions import (
    CRITICAL_FRACTION,  # noqa: F401 (its home is core.conventions; the plant's rule)
    OUTPUT_UNITS,  # noqa: F401 (re-exported for the plots)
    OUTPUTS,
    PARAM_NAMES,
    PATH_OUTPUTS,
    PATH_STATES,
    SIGNAL_UNITS,  # noqa: F401 (re-exported for the studies)
    STATES,
)
from .core.model import GRAVITY, lateral_acceleration
from .core.reprs import short_repr
from .errors import (
    CriticalSpeedError,
    DivergenceError,
    InputDivergenceError,
    NearCriticalSpeedWarning,
    OperatingPointError,
    VehicleParameterError,
    check_option,
)
from .vehicle import PARAMETER_RANGES, Vehicle, _range_message

if TYPE_CHECKING:
    import control as ct

__all__ = [
    "CRITICAL_FRACTION",
    "CRITICAL_MARGIN",
    "Handling",
    "LateralPlantFamily",
    "SPEED_RANGE",
    "below_critical",
    "near_critical",
    "divergence_cause",
    "explain_divergence",
    "check_below_critical",
    "check_speed",
    "validated_speeds",
    "critical_speed_on_locus",
    "critical_speeds",
    "handling",
    "lag_times",
    "lateral_plant",
    "lateral_plant_lpv",
    "path_model",
    "params_array",
    "path_outputs",
    "ROLL_INPUT",
    "roll_gains",
    "roll_gains_batch",
    "steady_state_derivative",
    "steady_state_steer",
    "steady_state_gains",
    "steady_state_gains_batch",
    "vehicle_params",
]

_NEUTRAL_RTOL = 1e-9
_NEAR_CRITICAL = 0.02
#: Relative margin below the critical speed v_c inside which no steady state is
#: given. The steady-state gains scale as 1/(1 - v_x^2/v_c^2), so a relative
#: rounding error eps in v_x or in the parameters becomes about
#: eps v_c/(2 (v_c - v_x)) in the gains: with v_x <= (1 - 1e-8) v_c that is at
#: most 5e7 eps, about 1e-8 relative, and never inf.
CRITICAL_MARGIN = 1e-8
#: Physical range of forward speeds [m/s], closed: 1 mm/s to 1 km/s.
SPEED_RANGE = (1e-3, 1e3)
#: Name of the road-roll input :math:`\phi` [rad] of the plants that take it
#: (``road_roll=True``; sign convention of :class:`lazyveh_ctrl.roads.Bank`).
ROLL_INPUT = "phi"


#: True while a caller that has validated its speeds runs the layers below it
#: (:func:`validated_speeds`).
_SPEEDS_VALIDATED = contextvars.ContextVar("lazyveh_ctrl_speeds_validated", default=False)


@contextlib.contextmanager
def validated_speeds() -> Iterator[None]:
    """Run a block whose speeds were validated once, at its edge: no :func:`check_speed` again.

    A caller that has checked its speed (:func:`lazyveh_ctrl.follow_road`
    does, once) runs the functions below it in this block; there
    :func:`check_speed` converts its input and checks nothing, so the speed
    travels down as a float or array in m/s and is validated once.

    Examples
    --------
    >>> with validated_speeds():
    ...     check_speed(22.0, single=True)
    22.0
    """
    token = _SPEEDS_VALIDATED.set(True)
    try:
        yield
    finally:
        _SPEEDS_VALIDATED.reset(token)


def check_speed(v_x, name: str = "v_x", *, single: bool = False):
    """Validate forward speeds: finite and within :data:`SPEED_RANGE` [m/s].

    Within :func:`validated_speeds` (the caller validated them at its edge)
    the speeds are converted only.

    Parameters
    ----------
    v_x : float or array_like
        Forward speed(s) [m/s].
    name : str
        Argument name used in the error message.
    single : bool
        Require one speed and return it as a float.

    Returns
    -------
    ndarray or float
        ``v_x`` as a float array; a float with ``single=True``.

    Raises
    ------
    OperatingPointError
        If a value is not a number (strings and bools are refused), not
        finite, or outside :data:`SPEED_RANGE` (1e-3 to 1e3 m/s), or if
        ``single`` and ``v_x`` is not a scalar.
    """
    if _SPEEDS_VALIDATED.get():
        arr = np.asarray(v_x, dtype=float)
        return float(arr) if single else arr
    return _validate_speed(v_x, name, single)


def _validate_speed(v_x, name: str, single: bool):
    """:func:`check_speed`'s checks: the one place a speed is validated."""
    kind = np.asarray(v_x).dtype.kind if not isinstance(v_x, str | bytes | bool) else "U"
    if kind not in "iuf":
        raise OperatingPointError(
            f"{name} must be a number or array of numbers in m/s, got {v_x!r}", argument=name)
    arr = np.asarray(v_x, dtype=float)
    low, high = SPEED_RANGE
    bad = ~np.isfinite(arr) | (arr < low) | (arr > high)
    if np.any(bad):
        value = float(arr[bad].flat[0]) if arr.ndim else float(arr)
        raise OperatingPointError(
            f"{name} must be finite, between {low:g} and {high:g} m/s, got {value!r}",
            argument=name)
    if single:
        if arr.ndim:
            raise OperatingPointError(
                f"{name} must be a single speed in m/s, got shape {arr.shape}", argument=name)
        return float(arr)
    return arr


def _stability(params) -> tuple[np.ndarray, np.ndarray]:
    """K [s^2/m^2] of each vehicle and its behaviour: +1 understeer, 0 neutral, -1 oversteer.

    K within a relative 1e-9 of the two terms whose difference it is (eq.
    1.31) is neutral, so that float noise is not called oversteer.
    """
    p = np.asarray(params, dtype=float)
    m, a1, a2, _, c1, c2 = np.moveaxis(p, -1, 0)
    k = derived.stability_factor(*np.moveaxis(p, -1, 0))
    scale = m / (a1 + a2) ** 2 * (a2 / c1 + a1 / c2)
    return k, np.where(np.abs(k) <= _NEUTRAL_RTOL * scale, 0, np.sign(k)).astype(int)


def critical_speeds(params) -> np.ndarray:
    r"""Critical speed :math:`v_c = \sqrt{-1/K}` of each vehicle [m/s], eq. (1.30).

    The one closed form of the package (the pole locus of :func:`handling`
    checks it independently).

    Parameters
    ----------
    params : array_like, shape (..., 6)
        Vehicle parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`),
        e.g. ``car.params`` or ``np.array([c.params for c in cars])``.

    Returns
    -------
    ndarray, shape (...)
        :math:`v_c` of each oversteer vehicle; ``inf`` for an understeer or
        neutral one (no critical speed), however large :math:`v_c` is.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle
    >>> float(critical_speeds(Vehicle.from_preset("oversteer-demo").params)).__round__(4)
    27.3861
    """
    p = np.asarray(params, dtype=float)
    _, code = _stability(p)
    out = np.full(np.shape(code), np.inf)
    over = code < 0
    if np.any(over):
        out[over] = derived.critical_speed(*np.moveaxis(p[over], -1, 0))
    return out


def below_critical(v_x, v_c) -> np.ndarray:
    """Whether each speed is below its critical speed by :data:`CRITICAL_MARGIN`.

    The one comparison of the package against the critical speed: every guard
    and every mask (the Monte Carlo's "no steady state here") calls it.

    Parameters
    ----------
    v_x : float or array_like
        Forward speed(s) [m/s].
    v_c : float or array_like
        Critical speed(s) [m/s], ``inf`` for a car without one; broadcast
        against ``v_x``.

    Returns
    -------
    ndarray of bool
        ``v_x < (1 - CRITICAL_MARGIN) v_c``, broadcast.
    """
    return np.asarray(v_x) < (1 - CRITICAL_MARGIN) * np.asarray(v_c)


def check_below_critical(v_x, v_c, *, name: str = "v_x", who="the vehicle",
                         why: str = "for a steady state to exist") -> None:
    """Refuse speeds at, above or within :data:`CRITICAL_MARGIN` of the critical speed.

    The one critical-speed guard: the plant, the maps, the saturating plant,
    the speed profiles, the follow runs and the studies all call it, and it
    raises one error type.

    Parameters
    ----------
    v_x : float or array_like
        Forward speed(s) [m/s].
    v_c : float or array_like
        Critical speed(s) [m/s] (:func:`critical_speeds`), ``inf`` for a car
        without one; broadcast against ``v_x``.
    name : str
        The argument the speeds came from, for the message.
    who : str or callable
        The car, for the message; a callable gets the flat index of the first
        offending entry (a batch of cars) and returns its description.
    why : str
        Why the speed must stay below, for the message.

    Raises
    ------
    CriticalSpeedError
        Naming the argument, the offending speed, the critical speed and the
        margin.
    """
    ok = below_critical(v_x, v_c)
    if np.all(ok):
        return
    shape = ok.shape
    i = int(np.flatnonzero(~ok)[0])
    v_bad = float(np.broadcast_to(np.asarray(v_x, dtype=float), shape).flat[i])
    v_crit = float(np.broadcast_to(np.asarray(v_c, dtype=float), shape).flat[i])
    car = who(i) if callable(who) else who
    raise CriticalSpeedError(
        f"{name} must be below the critical speed {v_crit:.6g} m/s of {car} by a relative "
        f"{CRITICAL_MARGIN:g} {why}, got {v_bad!r} m/s", argument=name)


def near_critical(v_x, v_c) -> np.ndarray:
    """Whether each speed is within 2 % of its critical speed (the near-critical band).

    The one place of that band: :func:`steady_state_gains` warns in it
    (:class:`~lazyveh_ctrl.errors.NearCriticalSpeedWarning`), and the
    inverse ICR says so when a point there fails another limit.

    Parameters
    ----------
    v_x : float or array_like
        Forward speed(s) [m/s].
    v_c : float or array_like
        Critical speed(s) [m/s], ``inf`` for a car without one; broadcast.

    Returns
    -------
    ndarray of bool
        ``v_x > 0.98 v_c``, broadcast.
    """
    return np.asarray(v_x) > (1 - _NEAR_CRITICAL) * np.asarray(v_c)


def divergence_cause(vehicle: Vehicle, v_x) -> str:
    """Why a run of ``vehicle`` passed the divergence bound, for its message.

    Near or above its critical speed (:func:`near_critical`, eq. 1.30) the
    motion diverges. Below it the car is stable, and the run grew because
    its inputs are beyond the model's range (a 1000-rad steer, a 1 mm
    radius, a huge initial state): saying "above the critical speed" there
    would send the user the wrong way.

    Parameters
    ----------
    vehicle : Vehicle
        The car (of a saturating tire: its linear critical speed).
    v_x : float or array_like
        The speeds [m/s] of the run up to the time it passed the bound.

    Returns
    -------
    str
        The cause, in a few words with the speeds.
    """
    return _divergence_verdict(vehicle, v_x)[1]


def _divergence_verdict(vehicle: Vehicle, v_x) -> tuple[bool, str]:
    """Whether the car diverges by itself (near or above v_c), and :func:`divergence_cause`."""
    v_c = float(critical_speeds(vehicle.params))
    v = float(np.max(v_x))
    if near_critical(v, v_c):
        return True, (f"the motion diverges: v_x reaches {v:.6g} m/s, near or above the "
                      f"critical speed {v_c:.6g} m/s of the car")
    below = (f"below its critical speed {v_c:.6g} m/s" if math.isfinite(v_c)
             else "it has no critical speed")
    return False, (f"the car is stable there (v_x up to {v:.6g} m/s, {below}): the inputs "
                   "(steer, curvature or initial state) drive it beyond the model's range")


def explain_divergence(error: DivergenceError, vehicles, labels, t, v_x) -> DivergenceError:
    """``error`` with its cause (:func:`divergence_cause`), for the trace it names.

    Near or above its critical speed the car diverges by itself: a
    :class:`~lazyveh_ctrl.errors.DivergenceError`, the run's result. Below
    it the inputs drove a stable car past the bound: an
    :class:`~lazyveh_ctrl.errors.InputDivergenceError`, also a bad input.

    Parameters
    ----------
    error : DivergenceError
        From :func:`lazyveh_ctrl.core.integrate.divergence_error`.
    vehicles, labels : sequence
        The car and the label of each trace.
    t : ndarray
        The time grid [s].
    v_x : ndarray, shape (trace, time)
        The speeds of each trace [m/s].
    """
    from .core.integrate import divergence_error

    i = list(labels).index(error.label) if error.label in labels else 0
    upto = np.asarray(v_x)[i][: int(np.searchsorted(t, error.time, side="right")) or 1]
    unstable, cause = _divergence_verdict(vehicles[i], upto)
    return divergence_error(error.label, error.time, error.states, cause,
                            kind=DivergenceError if unstable else InputDivergenceError)


def _vehicle_label(vehicle: Vehicle) -> str:
    return f"vehicle {vehicle.name or '(unnamed)'}"


def _check_below_critical(vehicle: Vehicle, v_x: np.ndarray) -> None:
    v_c = float(critical_speeds(vehicle.params))
    if not math.isfinite(v_c):
        return
    check_below_critical(v_x, v_c, who=_vehicle_label(vehicle))
    if np.any(near_critical(v_x, v_c)):
        warnings.warn(
            f"v_x = {float(np.max(v_x)):.6g} m/s is within {100 * _NEAR_CRITICAL:.0f} % of "
            f"the critical speed {v_c:.6g} m/s: steady-state gains are very large",
            NearCriticalSpeedWarning, stacklevel=4)


def steady_state_gains(vehicle: Vehicle, v_x, output: str | None = None) -> np.ndarray:
    r"""Steady-state responses S_y, S_r, S_beta, S_a, S_kappa (closed form).

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float or array_like
        Forward speed(s) [m/s], finite and > 0.
    output : str, optional
        One of ``'v_y', 'r', 'beta', 'a_y', 'kappa'`` to get that gain alone.

    Returns
    -------
    ndarray
        Shape ``np.shape(v_x) + (5,)``, last axis in the order of
        :data:`OUTPUTS`: S_y [m/s/rad], S_r [1/s], S_beta [-], S_a
        [m/s^2/rad], S_kappa [1/(m rad)]; or ``np.shape(v_x)`` with
        ``output``. Equals ``ct.dcgain(lateral_plant(vehicle, v_x))``.

    Raises
    ------
    OperatingPointError
        If a speed is not finite and > 0.
    CriticalSpeedError
        If a speed is at or above the critical speed of an oversteer
        vehicle, or within a relative :data:`CRITICAL_MARGIN` (1e-8) below
        it, where the gains lose their accuracy (never inf).

    Warns
    -----
    NearCriticalSpeedWarning
        Within 2 % of the critical speed.

    Notes
    -----
    The expressions are the DC gains :math:`G(0)` of the transfer functions
    derived by :func:`lazyveh_ctrl.symbolic.derive`, eqs. (1.21)-(1.24) and
    (1.40); for the chapter's vehicle they reduce to (1.62)-(1.66).

    Examples
    --------
    >>> car = Vehicle.from_preset("chapter")
    >>> S = steady_state_gains(car, 20.0)
    >>> round(float(S[3]), 2)  # S_a, eq. (1.74)
    104.35
    """
    gains = _steady_kernel("steady_state", vehicle, v_x)
    if output is None:
        return gains
    return gains[..., _output_index(output)]


def steady_state_derivative(vehicle: Vehicle, v_x) -> np.ndarray:
    """Slope G'(0) of each transfer function delta -> output at s = 0.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float or array_like
        Forward speed(s) [m/s].

    Returns
    -------
    ndarray
        Shape ``np.shape(v_x) + (5,)`` in :data:`OUTPUTS` order [output unit
        times s per rad]. Under a steer ramp of rate rho [rad/s] the response
        settles at the QSS value plus ``rho * G'(0)``.
    """
    return _steady_kernel("steady_state_derivative", vehicle, v_x)


def lag_times(vehicle: Vehicle, v_x) -> np.ndarray:
    r"""Lag times :math:`\tau = -G'(0)/G(0)` of each output [s].

    Under a slow ramp input the transient follows the QSS response delayed by
    ``tau`` (the closed form derived in :mod:`lazyveh_ctrl.symbolic`).

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float or array_like
        Forward speed(s) [m/s].

    Returns
    -------
    ndarray
        Shape ``np.shape(v_x) + (5,)`` in :data:`OUTPUTS` order. Where a DC
        gain is exactly zero (``beta`` at the tangent speed) the lag is
        undefined and that entry is ``nan``, by design; use
        :func:`steady_state_derivative` there.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = _steady_kernel("lag_times", vehicle, v_x)
    tau[~np.isfinite(tau)] = np.nan
    return tau


def _steady_kernel(name: str, vehicle: Vehicle, v_x) -> np.ndarray:
    """Evaluate a generated closed form below the critical speed, outputs last."""
    v = check_speed(v_x)
    _check_below_critical(vehicle, v)
    return getattr(derived, name)(*vehicle.params, v)


def steady_state_gains_batch(params, v_x) -> np.ndarray:
    """Steady-state gains of many vehicles at once (closed form, vectorised).

    Parameters
    ----------
    params : array_like, shape (n, 6)
        Vehicle parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`),
        e.g. ``np.array([car.params for car in cars])``.
    v_x : array_like, shape (n,)
        One speed per vehicle [m/s].

    Returns
    -------
    ndarray, shape (n, 5)
        As :func:`steady_state_gains`, one row per vehicle.

    Raises
    ------
    VehicleParameterError
        A row with a field outside its plausible range
        (:data:`lazyveh_ctrl.vehicle.PARAMETER_RANGES`), naming row and field.
    OperatingPointError, CriticalSpeedError
        As :func:`steady_state_gains`, naming the first offending row.
    """
    p = _check_params_rows(params)
    v = np.broadcast_to(check_speed(v_x), p.shape[:1])
    check_below_critical(v, critical_speeds(p), who=lambda i: f"vehicle {i}")
    return derived.steady_state(*p.T, v)


def _roll_kernel(params, v) -> np.ndarray:
    """Outputs of the steady state per unit sin(phi): ``C (-A^-1 E)``, ``E = (-g, 0)``."""
    a, _, c, _ = derived.state_space(*np.moveaxis(np.asarray(params, dtype=float), -1, 0), v)
    det = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    x = GRAVITY * np.stack([a[..., 1, 1], -a[..., 1, 0]], axis=-1) / det[..., None]
    return np.einsum("...ij,...j->...i", c, x)


def roll_gains(vehicle: Vehicle, v_x, output: str | None = None) -> np.ndarray:
    r"""Steady-state responses to the road roll, per unit :math:`\sin\phi`.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float or array_like
        Forward speed(s) [m/s].
    output : str, optional
        One of ``'v_y', 'r', 'beta', 'a_y', 'kappa'`` to get that gain alone.

    Returns
    -------
    ndarray
        Shape ``np.shape(v_x) + (5,)`` in :data:`OUTPUTS` order [m/s, rad/s,
        rad, m/s^2, 1/m per unit sin(phi)], or ``np.shape(v_x)`` with
        ``output``. The steady state at steer :math:`\delta` on a road rolled
        by :math:`\phi` is ``steady_state_gains * delta + roll_gains * sin(phi)``.

    Raises
    ------
    OperatingPointError, CriticalSpeedError
        As :func:`steady_state_gains`.

    Notes
    -----
    The roll enters eq. (1.14) as gravity along the road plane,
    :math:`\dot v_y = \ldots - g\sin\phi` (:func:`path_model`): its input
    column is :math:`E = (-g, 0)^T` per unit :math:`\sin\phi`, and the
    steady state is :math:`x = -A^{-1} E \sin\phi`, read through the outputs
    :math:`C` (the output ``a_y`` is the tires' force over the mass, what an
    accelerometer in the road plane reads: :math:`\dot v_y + r v_x +
    g\sin\phi`). For the yaw rate and the curvature the roll acts as a steer
    :math:`-K l g\sin\phi` (eq. 1.31's :math:`K`): ``roll_gains[..., 4] ==
    -K l g S_kappa``. Equals ``ct.dcgain`` of ``lateral_plant(...,
    road_roll=True)``'s ``phi`` column.

    Examples
    --------
    >>> car = Vehicle.from_preset("chapter")
    >>> round(float(roll_gains(car, 20.0, "a_y")), 6)   # g / (1 + K v_x^2)
    6.397826
    """
    v = check_speed(v_x)
    _check_below_critical(vehicle, v)
    gains = _roll_kernel(vehicle.params, v)
    if output is None:
        return gains
    return gains[..., _output_index(output)]


def roll_gains_batch(params, v_x) -> np.ndarray:
    """:func:`roll_gains` of many vehicles at once, one speed each: shape (n, 5).

    As :func:`steady_state_gains_batch` (the same checks of ``params`` and ``v_x``).
    """
    p = _check_params_rows(params)
    v = np.broadcast_to(check_speed(v_x), p.shape[:1])
    check_below_critical(v, critical_speeds(p), who=lambda i: f"vehicle {i}")
    return _roll_kernel(p, v)


def steady_state_steer(vehicle: Vehicle, v_x, kappa, phi=0.0) -> np.ndarray:
    r"""The steer of the steady state at path curvature ``kappa`` on a road rolled by ``phi``.

    The static law: :math:`\delta = (\kappa - S^\phi_\kappa \sin\phi)/S_\kappa`
    (eq. 1.40 with the roll's curvature gain of :func:`roll_gains`), which is
    :math:`\delta = l\kappa + K l\,(v_x^2\kappa + g\sin\phi)`: the
    kinematic steer :math:`l\kappa` plus the understeer gradient times the
    lateral acceleration relative to the road plane. On a banked arc at the
    speed whose :math:`a_y` the bank cancels (:math:`v_x^2\kappa = -g\sin\phi`)
    the steer is the kinematic :math:`l\kappa`.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float or array_like
        Speed(s) [m/s], below the critical speed.
    kappa, phi : float or array_like
        Path curvature [1/m] and road roll [rad] (:class:`lazyveh_ctrl.roads.Bank`'s sign),
        broadcast against ``v_x``.

    Returns
    -------
    ndarray
        Steer [rad].

    Examples
    --------
    >>> car = Vehicle.from_preset("chapter")
    >>> k, v = 0.01, 20.0
    >>> phi = math.asin(-v**2 * k / 9.81)        # the bank that cancels a_y
    >>> bool(abs(float(steady_state_steer(car, v, k, phi)) - car.wheelbase * k) < 1e-15)
    True
    """
    s_kappa = steady_state_gains(vehicle, v_x, "kappa")
    phi = np.asarray(phi, dtype=float)
    if not phi.any():
        return np.asarray(kappa, dtype=float) / s_kappa
    return (np.asarray(kappa, dtype=float)
            - roll_gains(vehicle, v_x, "kappa") * np.sin(phi)) / s_kappa


def _check_params_rows(params) -> np.ndarray:
    """Rows of vehicle parameters as floats, each field in PARAMETER_RANGES, or an error."""
    try:
        p = np.asarray(params, dtype=float)
    except (TypeError, ValueError):
        raise VehicleParameterError(
            f"params must be an array of numbers, shape (n, 6), got {params!r}") from None
    if p.ndim != 2 or p.shape[1] != len(PARAM_NAMES):
        raise VehicleParameterError(
            f"params must have shape (n, {len(PARAM_NAMES)}) in the order {PARAM_NAMES}, "
            f"got shape {p.shape}")
    low = np.array([PARAMETER_RANGES[k][0] for k in PARAM_NAMES])
    high = np.array([PARAMETER_RANGES[k][1] for k in PARAM_NAMES])
    bad = ~((p >= low) & (p <= high))  # nan too
    if bad.any():
        i, j = (int(k[0]) for k in np.nonzero(bad))
        raise VehicleParameterError(f"params[{i}]: {_range_message(PARAM_NAMES[j], p[i, j])}")
    return p


def _output_index(output: str) -> int:
    check_option("output", output, OUTPUTS)
    return OUTPUTS.index(output)


def _state_space_arrays(vehicle: Vehicle, v_x: float):
    return derived.state_space(*vehicle.params, v_x)


def lateral_plant(vehicle: Vehicle, v_x: float, *, road_roll: bool = False,
                  name: str | None = None) -> ct.StateSpace:
    r"""Linear bicycle model at one forward speed, eq. (1.14).

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float
        Forward speed [m/s], finite and > 0. Speeds above the critical speed
        are allowed: the plant is then unstable.
    road_roll : bool
        Add the road-roll input ``phi`` [rad] (:data:`ROLL_INPUT`) after
        ``delta``: gravity along the road plane, linearised on a flat road,
        :math:`\dot v_y \mathrel{+}= -g\phi` (the column of :func:`path_model`'s
        :math:`-g\sin\phi` at :math:`\phi = 0`; ``ct.dcgain`` of it is
        :func:`roll_gains`).
    name : str, optional
        System name (default from the vehicle name and speed).

    Returns
    -------
    control.StateSpace
        Input ``delta`` [rad] (and ``phi`` [rad]); states ``v_y`` [m/s], ``r`` [rad/s];
        outputs ``v_y, r, beta, a_y, kappa`` (eqs. 1.19, 1.70, 1.38).

    Examples
    --------
    >>> import control as ct
    >>> G = lateral_plant(Vehicle.from_preset("chapter"), 20.0)
    >>> G.input_labels, G.output_labels
    (['delta'], ['v_y', 'r', 'beta', 'a_y', 'kappa'])
    >>> round(float(ct.dcgain(G["r", "delta"])), 4)
    5.2174
    """
    import control as ct

    v = check_speed(v_x)
    if v.ndim:
        raise OperatingPointError(
            f"lateral_plant takes one speed v_x [m/s], got {v.size} speeds; for a speed "
            "grid use LateralPlantFamily(vehicle, v_x), the LPV family")
    v = float(v)
    a, b, c, d = _state_space_arrays(vehicle, v)
    inputs = ["delta"]
    if road_roll:
        b = np.column_stack([b, [-GRAVITY, 0.0]])
        d = np.column_stack([d, np.zeros(d.shape[0])])
        inputs.append(ROLL_INPUT)
    return ct.ss(a, b, c, d, inputs=inputs, states=list(STATES), outputs=list(OUTPUTS),
                 name=name or _system_name(vehicle, v))


def _system_name(vehicle: Vehicle, v_x: float) -> str:
    """``"chapter @ v_x=10 m/s"``: how python-control's plots label the system.

    python-control forbids ``.`` in system names, so a decimal point is
    written ``p``: ``"chapter @ v_x=12p5 m/s"``.
    """
    label = f"{vehicle.name or 'vehicle'} @ v_x={v_x:.6g} m/s"
    return label.replace(".", "p")


def lateral_plant_lpv(vehicle: Vehicle, *, road_roll: bool = False,
                      name: str | None = None) -> ct.NonlinearIOSystem:
    r"""The lateral plant as one LPV system, with v_x a scheduling input.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    road_roll : bool
        Add the road-roll input ``phi`` [rad] last: :math:`\dot v_y
        \mathrel{+}= -g\sin\phi` (as :func:`path_model`).
    name : str, optional
        System name (default ``"<vehicle> LPV"``).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_x`` [m/s] and ``delta`` [rad] (the order of every
        system of the package, as :func:`path_model`); states ``v_y, r``;
        outputs ``v_y, r, beta, a_y, kappa``. At each instant it is eq.
        (1.14) with :math:`A(v_x)`, :math:`B`, :math:`C(v_x)`, :math:`D`;
        frozen at a speed (``ct.linearize`` at ``u = (v_x, 0)``), its
        ``delta`` column is :func:`lateral_plant` there. The vehicle travels as ``params``
        (:func:`vehicle_params`).

    Examples
    --------
    >>> import control as ct
    >>> lpv = lateral_plant_lpv(Vehicle.from_preset("chapter"))
    >>> frozen = ct.linearize(lpv, [0.0, 0.0], [20.0, 0.0], copy_names=True)
    >>> frozen.input_labels, frozen.output_labels[:2]
    (['v_x', 'delta'], ['v_y', 'r'])
    """
    import control as ct

    def updfcn(t, x, u, params):
        a, b, _, _ = derived.state_space(*params_array(params), u[0])
        dx = a @ x + b[:, 0] * u[1]
        if road_roll:
            dx[0] -= GRAVITY * math.sin(u[2])
        return dx

    def outfcn(t, x, u, params):
        _, _, c, d = derived.state_space(*params_array(params), u[0])
        return c @ x + d[:, 0] * u[1]

    inputs = ["v_x", "delta"] + ([ROLL_INPUT] if road_roll else [])
    return ct.nlsys(updfcn, outfcn, inputs=inputs, states=list(STATES),
                    outputs=list(OUTPUTS), params=vehicle_params(vehicle),
                    name=name or f"{vehicle.name or 'vehicle'} LPV")


class LateralPlantFamily(Sequence):
    """The LPV family of lateral plants over a speed grid.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : array_like
        Speed grid [m/s], each within :data:`SPEED_RANGE`.

    Attributes
    ----------
    vehicle : Vehicle
    v_x : ndarray
        The speed grid [m/s].

    Examples
    --------
    >>> fam = LateralPlantFamily(Vehicle.from_preset("chapter"), [10.0, 20.0])
    >>> len(fam), fam.poles().shape
    (2, (2, 2))
    """

    def __init__(self, vehicle: Vehicle, v_x):
        self.vehicle = vehicle
        self.v_x = np.atleast_1d(check_speed(v_x)).astype(float)

    @functools.cached_property
    def systems(self) -> list[ct.StateSpace]:
        """The :func:`lateral_plant` at each speed (built on first use)."""
        return [lateral_plant(self.vehicle, v) for v in self.v_x]

    def __call__(self, v_x) -> ct.StateSpace:
        """The plant at any speed [m/s], exactly (the model is closed-form in v_x)."""
        return lateral_plant(self.vehicle, v_x)

    def __len__(self) -> int:
        return len(self.v_x)

    def __getitem__(self, index):
        return self.systems[index]

    def __iter__(self) -> Iterator[ct.StateSpace]:
        return iter(self.systems)

    def poles(self) -> np.ndarray:
        """Poles at each speed (the pole locus), shape (n_speeds, 2), sorted by real part.

        The eigenvalues of the state matrices, computed by numpy without
        building the python-control systems.
        """
        a, _, _, _ = _state_space_arrays(self.vehicle, self.v_x)
        return np.sort_complex(np.linalg.eigvals(a).astype(complex))

    def stable(self) -> np.ndarray:
        """Whether the plant is asymptotically stable at each speed, shape (n_speeds,).

        Every pole in the open left half-plane; an oversteer car loses this at
        its critical speed (eq. 1.30), where a pole reaches 0, and above it.

        Examples
        --------
        >>> fam = LateralPlantFamily(Vehicle.from_preset("oversteer-demo"), [20.0, 30.0])
        >>> fam.stable().tolist()
        [True, False]
        """
        return np.all(self.poles().real < 0, axis=-1)

    def dcgain(self) -> np.ndarray:
        """DC gains by python-control, shape (n_speeds, 5), :data:`OUTPUTS` order."""
        import control as ct

        return np.array([np.ravel(ct.dcgain(sys)) for sys in self.systems])

    def steady_state_gains(self) -> np.ndarray:
        """Closed-form steady-state gains at each speed, shape (n_speeds, 5).

        :func:`steady_state_gains` on the grid; equal to :meth:`dcgain`.
        """
        return steady_state_gains(self.vehicle, self.v_x)

    def frequency_response(self, omega=None, output: str = "r") -> list:
        """Frequency responses delta -> ``output`` at each speed.

        Returns a list of :class:`control.FrequencyResponseData`, one per
        speed, ready for :func:`control.bode_plot`.
        """
        import control as ct

        _output_index(output)
        out = []
        for sys in self.systems:
            sub = sys[output, "delta"]
            sub.name = sys.name  # not python-control's "<name>$indexed", for the legends
            out.append(ct.frequency_response(sub, omega))
        return out

    def __repr__(self) -> str:
        return short_repr(self, "vehicle", "v_x")


@dataclasses.dataclass(frozen=True)
class Handling:
    """Steer behaviour of a vehicle (see :func:`handling`).

    Attributes
    ----------
    stability_factor : float
        K [s^2/m^2], eq. (1.31).
    steer_behaviour : str
        ``'understeer'`` (K > 0), ``'neutral'`` or ``'oversteer'`` (K < 0).
    characteristic_speed : float or None
        sqrt(1/K) [m/s] for understeer, else None.
    critical_speed : float
        sqrt(-1/K), eq. (1.30) [m/s], where a pole of the lateral plant
        crosses zero (:func:`critical_speeds`); ``inf`` for an understeer or
        neutral car, which has none. :func:`critical_speed_on_locus` finds the
        same speed on the pole locus, independently.
    tangent_speed : float or None
        Speed where S_beta = 0 [m/s]; None if it is at or above the critical
        speed.
    """

    vehicle: Vehicle
    stability_factor: float
    steer_behaviour: str
    characteristic_speed: float | None
    critical_speed: float
    tangent_speed: float | None

    def tangent_point(self, v_x, delta=None) -> np.ndarray:
        r"""Longitudinal body coordinate x_0 of the tangent point [m].

        Parameters
        ----------
        v_x : float or array_like
            Speed(s) [m/s], below the critical speed.
        delta : float or array_like, optional
            Steer angle [rad]. Without it the small-steer limit is returned.

        Notes
        -----
        Eq. (1.78): :math:`x_0 = -\sin(\delta S_\beta)/(\delta S_\kappa)`,
        whose limit for small steer is :math:`-S_\beta/S_\kappa`.
        """
        gains = steady_state_gains(self.vehicle, v_x)
        x_0, _ = kinematics.steady_state_icr(0.0 if delta is None else delta, gains[..., 2],
                                  gains[..., 4])
        return x_0

    def __repr__(self) -> str:
        return short_repr(self, "vehicle", "stability_factor", "steer_behaviour",
                          "characteristic_speed", "critical_speed", "tangent_speed")

    def plot(self, ax=None, **kw):
        """Draw the steady-state responses against speed, these speeds marked.

        :func:`lazyveh_ctrl.plotting.plot_steady_state_responses` on this result.

        Parameters
        ----------
        ax : array of matplotlib.axes.Axes, optional
            One axes per output; default a new figure.
        **kw
            Passed to :func:`~lazyveh_ctrl.plotting.plot_steady_state_responses`
            (``v_x``, ``outputs``).

        Returns
        -------
        lazyveh_ctrl.plotting.base.PlotResult
            A ``ct.ControlPlot``.
        """
        from .plotting.handling import plot_steady_state_responses  # matplotlib when drawing

        return plot_steady_state_responses(self, ax=ax, **kw)


def critical_speed_on_locus(vehicle: Vehicle, v_x_max: float | None = None) -> float:
    """The speed where the largest real part of the plant's poles crosses zero [m/s].

    The pole-locus route to the critical speed, independent of the closed
    form :func:`critical_speeds` (eq. 1.30) that the package uses as the
    value; the tests compare the two.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x_max : float, optional
        Top of the searched range [m/s]; default 1 km/s, or 10 times the
        closed form if that is higher.

    Returns
    -------
    float
        The crossing speed, found by Brent's method on a 400-point geometric
        grid from 0.05 m/s; ``inf`` if no pole crosses zero in the range.

    Examples
    --------
    >>> round(critical_speed_on_locus(Vehicle.from_preset("oversteer-demo")), 6)
    27.386128
    """
    if v_x_max is None:
        v_c = float(critical_speeds(vehicle.params))
        v_x_max = max(1e3, 10 * v_c) if math.isfinite(v_c) else 1e3

    def top(v):
        a, _, _, _ = _state_space_arrays(vehicle, v)
        return np.max(np.linalg.eigvals(a).real, axis=-1)

    grid = np.geomspace(0.05, v_x_max, 400)
    values = top(grid)
    sign_change = np.nonzero((values[:-1] < 0) & (values[1:] >= 0))[0]
    if sign_change.size == 0:
        return math.inf
    i = sign_change[0]
    # Only an oversteer car gets here: scipy.optimize is not paid otherwise.
    from scipy import optimize

    return float(optimize.brentq(top, grid[i], grid[i + 1], xtol=1e-14, rtol=1e-15))


def handling(vehicle: Vehicle) -> Handling:
    """Stability factor, steer behaviour and the characteristic speeds.

    Parameters
    ----------
    vehicle : Vehicle
        The car.

    Returns
    -------
    Handling
        K, understeer/neutral/oversteer (with a relative tolerance of 1e-9 on
        K so that float noise is not called oversteer), the characteristic
        speed sqrt(1/K), the critical speed sqrt(-1/K) (``inf`` if none;
        eqs. 1.29-1.31), and the tangent speed (None if at or above the
        critical speed).

    Examples
    --------
    >>> h = handling(Vehicle.from_preset("oversteer-demo"))
    >>> h.steer_behaviour, round(h.critical_speed, 3)
    ('oversteer', 27.386)
    """
    k, code = _stability(vehicle.params)
    k = float(k)
    behaviour = {1: "understeer", 0: "neutral", -1: "oversteer"}[int(code)]
    v_c = float(critical_speeds(vehicle.params))
    v_t = float(derived.tangent_speed(*vehicle.params))
    if not below_critical(v_t, v_c):
        v_t = None
    return Handling(
        vehicle=vehicle,
        stability_factor=k,
        steer_behaviour=behaviour,
        characteristic_speed=math.sqrt(1 / k) if behaviour == "understeer" else None,
        critical_speed=v_c,
        tangent_speed=v_t,
    )




def path_outputs(params, v_x, delta, states, outputs=None) -> np.ndarray:
    """Outputs of the path model from states and inputs (numpy, vectorised).

    Parameters
    ----------
    params : array_like, shape (6,) or (..., 6)
        Vehicle parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`);
        ``params[..., k]`` must broadcast against each state component, e.g.
        shape (n_traces, 1, 6) for states of shape (5, n_traces, n_times).
    v_x, delta : array_like
        Inputs [m/s], [rad], broadcast against the state components.
    states : array_like, shape (5, ...)
        ``(v_y, r, X, Y, psi)``.
    outputs : sequence of str, optional
        The outputs to compute, in this order (names of :data:`PATH_OUTPUTS`);
        default all. Only what they need is computed.

    Returns
    -------
    ndarray, shape (len(outputs), ...)
        :data:`PATH_OUTPUTS` (or ``outputs``). Where the path curvature is
        exactly zero (straight driving has no ICR) all four ICR outputs are
        ``+inf``.
    """
    names = PATH_OUTPUTS if outputs is None else tuple(outputs)
    rows = {name: i for i, name in enumerate(names)}
    v_y, r, x, y, psi = np.asarray(states, dtype=float)
    p = np.asarray(params, dtype=float)
    shape = np.broadcast_shapes(np.shape(v_y), np.shape(v_x), np.shape(delta),
                                np.shape(p[..., 0]))
    # Filled row by row: no stacked temporaries (batches can be GBs).
    out = np.empty((len(names),) + shape)
    for name, state in zip(PATH_STATES, (v_y, r, x, y, psi), strict=True):
        if name in rows:
            out[rows[name]] = state
    icr = [n for n in ("x_0", "y_0", "X_0", "Y_0") if n in rows]
    if "a_y" in rows:
        out[rows["a_y"]] = lateral_acceleration(p, v_x, v_y, r, delta)     # (1.69)
    if "beta" in rows or icr:                                               # (1.19)
        beta = np.divide(v_y, v_x, out=out[rows["beta"], ...] if "beta" in rows else None)
    if "kappa" in rows or icr:                                              # (1.38)
        kappa = np.divide(r, v_x, out=out[rows["kappa"], ...] if "kappa" in rows else None)
    if icr:
        # written into their rows (a temporary where not asked for)
        def row(name):
            return out[rows[name], ...] if name in rows else np.empty(shape)

        with np.errstate(divide="ignore", invalid="ignore"):
            x_0, y_0 = kinematics.body_icr(beta, kappa, out=(row("x_0"), row("y_0")))  # (1.41)
            if "X_0" in rows or "Y_0" in rows:                              # (1.46)-(1.47)
                kinematics.global_icr(x_0, y_0, psi, x, y, out=(row("X_0"), row("Y_0")))
        straight = kappa == 0
        if straight.any():
            for name in icr:
                # Straight driving has no ICR: +inf there (never nan).
                np.copyto(out[rows[name], ...], np.inf, where=straight)
    return out


def path_model(vehicle: Vehicle, *, icr: bool = False, road_roll: bool = False,
               name: str | None = None) -> ct.NonlinearIOSystem:
    r"""The 5-state path model of eq. (1.55) as a python-control system.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    icr : bool
        Also output the body-frame ICR ``x_0, y_0`` (1.41-1.42) and the
        global ICR ``X_0, Y_0`` (1.48-1.49). They are infinite when the car
        drives straight (no ICR), which python-control's interconnections and
        ``ct.linearize`` cannot carry (0 * inf is nan); so they are off by
        default, and every output is then finite for every finite state and
        every input with ``v_x > 0``.
    road_roll : bool
        Add the road-roll input ``phi`` [rad] (:data:`ROLL_INPUT`) after
        ``delta``: the roll of the road under the car about its forward
        axis, positive where the road falls to the right
        (:class:`lazyveh_ctrl.roads.Bank`: OpenDRIVE's superelevation, and
        the sign of openpilot's ``VehicleModel`` road roll). Gravity along the
        road plane adds :math:`-g\sin\phi` to :math:`\dot v_y` (the car's
        heading relative to the road is taken as small, and the tires' loads
        as :math:`m g`: the linear tire does not see :math:`\cos\phi`).
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_x`` [m/s], ``delta`` [rad] (and ``phi`` [rad]); states
        ``v_y, r, X, Y, psi``; outputs the states plus ``beta`` (1.19),
        ``a_y`` (1.69: the tires' lateral force over the mass, which on a
        banked road is :math:`\dot v_y + r v_x + g\sin\phi`, the lateral
        acceleration relative to the road plane), ``kappa`` (1.38) and, with
        ``icr``, ``x_0, y_0, X_0, Y_0``. The lateral coefficients use the
        instantaneous ``v_x``.

    Notes
    -----
    .. math::

        \dot v_y = \frac{C_\beta}{m v_x} v_y + \left(\frac{C_r}{m} - v_x\right) r
        + \frac{C_\delta}{m}\delta,\quad
        \dot r = \frac{D_\beta}{I_z v_x} v_y + \frac{D_r}{I_z} r
        + \frac{D_\delta}{I_z}\delta

        \dot X = v_x\cos\psi - v_y\sin\psi,\quad
        \dot Y = v_x\sin\psi + v_y\cos\psi,\quad \dot\psi = r

    ``ct.input_output_response`` on this system is the reference engine of
    :func:`lazyveh_ctrl.simulate`.

    The vehicle travels as python-control's ``params`` (the physical keys
    of :meth:`Vehicle.to_dict`), as in python-control's
    ``steering-gainsched.py``: ``ct.input_output_response(sys, T, U, X0,
    params={"mass": 1200.0})`` simulates another car with the same system.
    The update and output functions read every parameter from ``params``;
    none has a default of its own.

    Examples
    --------
    >>> import control as ct
    >>> sys = path_model(Vehicle.from_preset("chapter"))
    >>> sys.params["cornering_stiffness_rear"]
    60000.0
    """
    import control as ct

    from .core.model import state_matrices

    def updfcn(t, x, u, params):
        v_x, delta = u[0], u[1]
        a, b = state_matrices(params_array(params), v_x)
        v_y, r, _, _, psi = x
        c, s = math.cos(psi), math.sin(psi)
        roll = GRAVITY * math.sin(u[2]) if road_roll else 0.0
        return np.array([a[0, 0] * v_y + a[0, 1] * r + b[0] * delta - roll,
                         a[1, 0] * v_y + a[1, 1] * r + b[1] * delta,
                         v_x * c - v_y * s, v_x * s + v_y * c, r])

    outputs = PATH_OUTPUTS if icr else PATH_OUTPUTS[:-4]

    def outfcn(t, x, u, params):
        return path_outputs(params_array(params), u[0], u[1], x, outputs)

    inputs = ["v_x", "delta"] + ([ROLL_INPUT] if road_roll else [])
    return ct.nlsys(updfcn, outfcn, inputs=inputs, states=list(PATH_STATES),
                    outputs=list(outputs), params=vehicle_params(vehicle),
                    name=name or f"{vehicle.name or 'vehicle'}_path".replace(".", "p"))


def vehicle_params(vehicle: Vehicle) -> dict[str, float]:
    """The physical parameters of a vehicle as python-control ``params`` [SI units].

    The keys of :meth:`Vehicle.to_dict` that are physical
    (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`).
    """
    return {k: float(getattr(vehicle, k)) for k in PARAM_NAMES}


def params_array(params) -> np.ndarray:
    """python-control ``params`` as the core's parameter array, every key required.

    Parameters
    ----------
    params : mapping
        Holds every key of :data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`
        (other keys, e.g. ``name``, are ignored).

    Returns
    -------
    ndarray, shape (6,)

    Raises
    ------
    VehicleParameterError
        If a key is missing (there are no defaults).
    """
    try:
        return np.array([params[k] for k in PARAM_NAMES], dtype=float)
    except KeyError as exc:
        missing = [k for k in PARAM_NAMES if k not in params]
        raise VehicleParameterError(
            f"params must hold every vehicle parameter ({', '.join(PARAM_NAMES)}); "
            f"missing {missing}") from exc
