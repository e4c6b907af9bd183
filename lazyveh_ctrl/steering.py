r"""Steering laws for road following (Sect. 1.3.4) and path-error feedback.

Feed-forward laws map the road, driven at a constant speed :math:`v_x`, to a
steer history :math:`\delta(t)`; the reference point moves along the road at
:math:`s = v_x t`:

``"static"``
    the chapter's law, :math:`\delta = \kappa(s)/S_\kappa(v_x)` (eq. 1.40);
``"preview"``
    the static law read ahead by the lag :math:`\tau` of the path curvature,
    :math:`\delta(t) = \kappa(s + v_x\tau)/S_\kappa`, so that the car's path
    curvature (and not its yaw rate) follows the road;
``"inverse"``
    the exact dynamic inverse of the biproper transfer function from
    :math:`\delta` to the path curvature :math:`a_y/v_x^2` (eq. 1.69),
    driven by the road curvature. It is refused where its zeros are not in
    the open left half plane (they become poles of the inverse). It needs
    no steady state: it exists and is stable above an oversteer car's
    critical speed too (:func:`inverse_system`).

The static and preview laws steer the car's steady state (:math:`1/S_\kappa`
and its lag), which an oversteer car has only below its critical speed
(:data:`STEADY_STATE_LAWS`, :func:`check_law_speed`).

Feedback is a linear quadratic regulator on the path errors of the bicycle
(:func:`path_error_model`, the error-dynamics form of Rajamani, *Vehicle
Dynamics and Control*, Sect. 2.5/3.2), scheduled over :math:`v_x`
(:func:`lqr_schedule`), built with :func:`control.create_statefbk_iosystem`
and closed around the path model (1.55) with :func:`control.interconnect`
(:func:`closed_loop_system`); :func:`loop_transfer` breaks the loop at
``delta`` for :func:`control.stability_margins`.

Steer signals are sampled on a time grid and linear between samples (the
convention of :mod:`lazyveh_ctrl.simulation`); every sample is exact.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping

import control as ct
import numpy as np

from .actuator import PADE_ORDER, Actuator, actuator_system, check_pade_order, linear_system
from .core import geometry
from .core.closedloop import ERROR_STATES, foh_response, lpv_response, path_errors, stage_times
from .core.conventions import LAWS, OUTPUTS
from .core.model import GRAVITY, lateral_acceleration
from .core.reprs import short_repr
from .errors import (
    LazyVehError,
    NonMinimumPhaseError,
    OperatingPointError,
    OptionError,
    check_option,
)
from .plant import (
    ROLL_INPUT,
    below_critical,
    check_below_critical,
    check_speed,
    critical_speeds,
    lag_times,
    lateral_plant,
    params_array,
    path_model,
    roll_gains,
    steady_state_gains,
    steady_state_steer,
    vehicle_params,
)
from .roads import Road
from .speed_profile import SpeedProfile
from .vehicle import Vehicle

__all__ = [
    "ERROR_STATES",
    "DESIGN_PADE_ORDER",
    "LAGS",
    "FeedForward",
    "LQRDesign",
    "STEADY_STATE_LAWS",
    "check_bryson",
    "check_law_speed",
    "clear_caches",
    "closed_loop_system",
    "curvature_gain",
    "feedforward",
    "inverse_system",
    "invert_biproper",
    "loop_transfer",
    "lqr_gain",
    "lqr_schedule",
    "path_curvature_tf",
    "actuator_error_model",
    "anti_windup",
    "INTEGRAL_TIME",
    "path_error_model",
    "preview_time",
    "road_error_system",
    "state_feedback",
]

#: Which lag the preview law uses: the path curvature a_y/v_x^2 or the yaw-rate curvature r/v_x.
LAGS = ("path", "yaw")
_LAG_OUTPUT = {"path": "a_y", "yaw": "kappa"}

#: Default LQR weights by Bryson's rule (the ``bryson=`` of :func:`lqr_gain`):
#: the largest wanted e_y [m], e_y_dot [m/s], e_psi [rad], e_psi_dot [rad/s]
#: and steer delta [rad].
BRYSON = {"e_y": 0.02, "e_y_dot": 0.2, "e_psi": 0.02, "e_psi_dot": 0.2, "delta": 0.01}
#: Order of the Pade approximant of the actuator's delay in the LQR's design model
#: (:func:`actuator_error_model`): the states the controller carries as its model of
#: the delay. 1: on the chapter car with T_d = 0.2 s, tau_s = 0.1 s, order 2 at 30 m/s
#: and up (3 and up from 20 m/s) put the model's phase error at 17-30 rad/s into the
#: loop (gain crossovers there, and a delay margin below 0 against the exact delay,
#: :mod:`lazyveh_ctrl.margins`); order 1 crosses over once, at 3.7-6.4 rad/s, 5-40 m/s.
DESIGN_PADE_ORDER = 1
#: The anti-windup loop's Bryson steer bound relative to the LQR's (:func:`anti_windup`):
#: a low-gain LQR (steer weight 10^4 times the LQR's). On the ``lane-change`` road at
#: 15 m/s with a 5 deg/s rate limit, inverse + LQR's max cross-track error against the
#: bound: 0.1 -> 7.45 m, 0.032 -> 1.70 m, 0.01 -> 1.61 m, 0.0032 -> 1.83 m (1: none,
#: 22.3 m; the open-loop inverse law 3.60 m, the static one 1.54 m).
WINDUP_STEER_BOUND = 0.01
#: Bryson's bound on the integral of the cross-track error of an LQR with integral action
#: (``lqr_gain(..., integral=True)``), in units of ``BRYSON["e_y"]`` times this time [s]:
#: the largest wanted e_y held for one second.
INTEGRAL_TIME = 1.0
#: Default scheduling grid of the LQR gains [m/s].
SCHEDULE_V_X = tuple(float(v) for v in np.arange(4.0, 42.0, 2.0))


#: The laws that steer the steady state (1/S_kappa, eq. 1.40, and its lag): they need one,
#: and an oversteer car has none at or above its critical speed; the inverse law needs none.
STEADY_STATE_LAWS = ("static", "preview")
#: What of the laws takes a banked road (:meth:`lazyveh_ctrl.roads.Road.check_flat`): the
#: steady state on the rolled road, :func:`lazyveh_ctrl.plant.steady_state_steer`.
_BANKED_LAWS = ("the static, preview and inverse laws (the inverse, and any law along a "
                "speed profile, without an actuator it knows)")


def check_law_speed(vehicle: Vehicle, v_x, law: str) -> None:
    r"""Refuse a law that needs a steady state at a speed that has none.

    The static and preview laws (:data:`STEADY_STATE_LAWS`) steer
    :math:`\kappa/S_\kappa` (eq. 1.40), the steady state of the road's
    curvature, and the preview reads it a lag ahead; an oversteer car has
    no steady state at or above its critical speed :math:`v_c` (eq. 1.30).
    The inverse law needs none (:func:`inverse_system`) and is never refused
    here.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model.
    v_x : float or array_like
        Speed(s) [m/s].
    law : {'static', 'preview', 'inverse'}
        The law.

    Raises
    ------
    CriticalSpeedError
        ``law`` needs a steady state and a speed is not below :math:`v_c`
        (the one guard, :func:`lazyveh_ctrl.plant.check_below_critical`); the
        message names the law and the inverse law, which runs there.
    OptionError
        An unknown ``law``.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle
    >>> car = Vehicle.from_preset("oversteer-demo")
    >>> check_law_speed(car, 33.0, "inverse")
    >>> check_law_speed(car, 33.0, "static")
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.errors.CriticalSpeedError: v_x must be below the critical speed 27.3861 m/s
    of vehicle oversteer-demo by a relative 1e-08 for the static law, which steers the
    steady state ...
    """
    check_option("law", law, LAWS)
    if law in STEADY_STATE_LAWS:
        check_below_critical(
            v_x, critical_speeds(vehicle.params), who=f"vehicle {vehicle.name or '(unnamed)'}",
            why=f"for the {law} law, which steers the steady state (delta = kappa/S_kappa, "
                "eq. 1.40): there is none at or above it, and the inverse law needs none")


def curvature_gain(vehicle: Vehicle, v_x) -> float:
    r"""Curvature response :math:`S_\kappa(v_x)` [1/(m rad)], eq. (1.40)."""
    return float(steady_state_gains(vehicle, check_speed(v_x, single=True), "kappa"))


def preview_time(vehicle: Vehicle, v_x, lag: str = "path") -> float:
    r"""Preview time :math:`\tau` of the preview law [s].

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model.
    v_x : float or array_like
        Speed(s) [m/s].
    lag : {'path', 'yaw'}
        ``'path'``: the lag :math:`-G'(0)/G(0)` of the path curvature
        :math:`a_y/v_x^2` (the lag of ``a_y``); ``'yaw'``: that of the
        yaw-rate curvature :math:`r/v_x` (the plant's ``kappa`` output).

    Returns
    -------
    float or ndarray
        :math:`\tau` from :func:`lazyveh_ctrl.lag_times` (symbolic model), one
        per speed.

    Raises
    ------
    OptionError
        An unknown ``lag``.
    """
    check_option("lag", lag, LAGS)
    if np.ndim(v_x) == 0:
        tau = lag_times(vehicle, check_speed(v_x, single=True))
        return float(tau[OUTPUTS.index(_LAG_OUTPUT[lag])])
    return lag_times(vehicle, check_speed(v_x))[..., OUTPUTS.index(_LAG_OUTPUT[lag])]


def path_curvature_tf(vehicle: Vehicle, v_x) -> ct.TransferFunction:
    r"""Transfer function from steer to path curvature, :math:`a_y/v_x^2`.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float
        Speed [m/s].

    Returns
    -------
    control.TransferFunction
        Input ``delta`` [rad], output ``kappa_path`` [1/m]; biproper (the
        front tire force reaches :math:`a_y` directly, eq. 1.69), minimal.

    Notes
    -----
    At constant :math:`v_x` the curvature of the mass-centre path is
    :math:`(\dot\psi + \dot\beta)/v_x = (r + \dot v_y/v_x)/v_x = a_y/v_x^2`
    to first order in the side slip; its DC gain is :math:`S_\kappa`.
    """
    v = check_speed(v_x, single=True)
    g = lateral_plant(vehicle, v)["a_y", "delta"]
    p = ct.minreal(ct.tf(g) / v**2, verbose=False)
    return ct.tf(p.num[0][0], p.den[0][0], inputs="delta", outputs="kappa_path",
                 name=f"kappa_path_vx_{v:g}".replace(".", "p"))


def invert_biproper(sys, *, what: str = "system") -> ct.StateSpace:
    r"""Exact inverse of a biproper SISO system.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        Biproper (nonzero feed-through), SISO.
    what : str
        Description used in error messages.

    Returns
    -------
    control.StateSpace
        :math:`A - B D^{-1} C,\ B D^{-1},\ -D^{-1} C,\ D^{-1}`; its poles are
        the zeros of ``sys``.

    Raises
    ------
    LazyVehError
        If ``sys`` is not SISO or not biproper.
    NonMinimumPhaseError
        If a zero of ``sys`` has real part >= 0: the inverse would be
        unstable.
    """
    s = ct.ss(sys)
    if s.ninputs != 1 or s.noutputs != 1:
        raise LazyVehError(f"{what}: sys must be SISO, got {s.ninputs} inputs, {s.noutputs} "
                           "outputs")
    d = float(s.D[0, 0])
    if d == 0.0:
        raise LazyVehError(f"{what}: sys must be biproper (D != 0) to be inverted, got D = 0")
    zeros = np.atleast_1d(s.zeros())
    bad = zeros[np.real(zeros) >= 0]
    if bad.size:
        raise NonMinimumPhaseError(
            f"{what} has zero(s) {np.array2string(bad, precision=6)} [1/s] with real part >= 0:"
            " its inverse is unstable; the inverse feed-forward needs all zeros in Re s < 0")
    a, b, c = s.A, s.B, s.C
    return ct.ss(a - b @ c / d, b / d, -c / d, np.array([[1.0 / d]]))


def inverse_system(vehicle: Vehicle, v_x) -> ct.StateSpace:
    r"""Dynamic feed-forward: the inverse of :func:`path_curvature_tf`.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model.
    v_x : float
        Speed [m/s].

    Returns
    -------
    control.StateSpace
        Input ``kappa_ref`` [1/m], output ``delta`` [rad], states ``xi[0],
        xi[1]``; DC gain :math:`1/S_\kappa`.

    Raises
    ------
    NonMinimumPhaseError
        If a zero of :math:`a_y/\delta` at this speed has real part >= 0
        (message names the speed and the zeros); the bicycle of eq. (1.14)
        has none (Notes).

    Notes
    -----
    The inverse needs no steady state, so it exists at and above an
    oversteer car's critical speed :math:`v_c`, and it is stable there. Its
    poles are the zeros of :math:`P(s) = a_y/(v_x^2\delta)` (eq. 1.69), not
    its poles: from eq. (1.14) the numerator of :math:`a_y/\delta` is
    :math:`(C_1/m)\,(s^2 + \frac{C_2 a_2 l}{I_z v_x} s + \frac{C_2 l}{I_z})`,
    the same polynomial as the numerator of :math:`P`, whose coefficients are
    all > 0 at every speed: both zeros lie in the open left half plane,
    :math:`\mathrm{Re}\,z = -C_2 a_2 l/(2 I_z v_x)` and
    :math:`|z|^2 = C_2 l/I_z`, whatever the sign of the stability factor
    :math:`K`. The critical speed moves a pole of :math:`P`, which becomes
    a zero of the inverse: at :math:`v_c` the inverse has a zero at
    :math:`s = 0` (its DC gain :math:`1/S_\kappa = l(1 + K v_x^2)` is 0 there,
    finite: no singularity), above it :math:`1/S_\kappa < 0` and the zero is
    in the right half plane, which makes the inverse non-minimum-phase but
    not unstable. The oversteer demo car at :math:`1.2\,v_c` (32.86 m/s):
    plant poles -7.947 and +0.699 1/s, inverse poles (the zeros of
    :math:`P`) :math:`-1.383 \pm 9.434j` 1/s (``tests/test_above_critical.py``).
    Feed-forward alone cannot hold the unstable car: a model error excites
    the plant's pole at +0.699 1/s, which grows (see
    ``docs/tutorials/path_following.rst``); feedback holds it.

    Examples
    --------
    >>> import control as ct
    >>> from lazyveh_ctrl import Vehicle
    >>> car = Vehicle.from_preset("chapter")
    >>> inv = inverse_system(car, 22.0)
    >>> bool(abs(ct.dcgain(inv) * curvature_gain(car, 22.0) - 1) < 1e-12)
    True
    """
    v = check_speed(v_x, single=True)
    inv = invert_biproper(path_curvature_tf(vehicle, v),
                          what=f"a_y/(v_x^2 delta) of vehicle {vehicle.name or '(unnamed)'} "
                               f"at v_x = {v:g} m/s")
    return ct.ss(inv.A, inv.B, inv.C, inv.D, inputs=["kappa_ref"], outputs=["delta"],
                 states=[f"xi[{i}]" for i in range(inv.nstates)],
                 name=f"inverse_vx_{v:g}".replace(".", "p"))


@dataclasses.dataclass(frozen=True)
class FeedForward:
    r"""A feed-forward steer history and the controller model's nominal response.

    Attributes
    ----------
    law : str
        ``'static'``, ``'preview'`` or ``'inverse'``.
    v_x : float or ndarray
        Speed [m/s]; along a speed profile, :math:`v_x(t)` at ``time``.
    time : ndarray
        Sample times [s]; the signals are linear in between.
    delta : ndarray
        Steer [rad], exact at the samples.
    kappa_ref : ndarray
        Curvature the law was driven with [1/m] (previewed for ``'preview'``).
    v_y, r : ndarray
        The controller model's response to ``delta`` [m/s], [rad/s], from the
        steady state of the initial road curvature. At or above an oversteer
        model's critical speed (the inverse law) there is no steady state and
        that response grows at the unstable pole: the inverse's own state
        from rest, the motion whose path curvature is ``kappa_ref`` exactly.
    preview_time : float or ndarray
        :math:`\tau` [s] (0 unless ``'preview'``); along a speed profile
        :math:`\tau(v_x(t))` at ``time``.
    a_x : float or ndarray
        Longitudinal acceleration :math:`\dot v_x` at ``time`` [m/s^2] (0 at
        constant speed).
    actuator : Actuator or None
        The actuator the law knows (compensates); None: the ideal one.
    wheel : ndarray or None
        The wheel steer the known actuator makes of ``delta`` [rad] (delayed
        and lagged), which drives ``v_y, r``; None: ``delta`` itself.
    before : (ndarray, ndarray) or None
        ``(times, delta)``: the law's command before the run [s], [rad], at
        times <= 0, linear between them and held before the first: what a
        delay reads at the start. None: ``delta[0]`` held.
    roll : ndarray or None
        The road roll :math:`\phi` under the reference point at ``time``
        [rad] on a banked road (:meth:`lazyveh_ctrl.roads.Road.roll`), which
        drives ``v_y, r`` with the steer; None on a flat road.
    """

    law: str
    v_x: float
    time: np.ndarray
    delta: np.ndarray
    kappa_ref: np.ndarray
    v_y: np.ndarray
    r: np.ndarray
    preview_time: float | np.ndarray = 0.0
    a_x: float | np.ndarray = 0.0
    actuator: Actuator | None = None
    wheel: np.ndarray | None = None
    before: tuple | None = None
    roll: np.ndarray | None = None

    def command_before(self, times) -> np.ndarray:
        """The law's command at times <= 0 [s] (``before``), as the car drove up to the run [rad].

        The static and preview laws read the road (held at its start) at their
        lookahead, the inverse law the steady state of the initial curvature,
        and the inverse that knows the actuator its own steer ``T_d`` ahead.
        """
        t = np.asarray(times, dtype=float)
        if self.before is None:
            return np.full(t.shape, float(np.ravel(self.delta)[0]))
        return np.interp(t, *self.before)

    @property
    def delta_wheel(self) -> np.ndarray:
        """The model's wheel steer [rad]: ``wheel``, or ``delta`` with an ideal actuator."""
        return self.delta if self.wheel is None else self.wheel

    def error_reference(self, vehicle: Vehicle) -> np.ndarray:
        r"""Nominal path errors of the model on the road, shape (4, n_t).

        ``e_y = e_y_dot = 0`` and :math:`e_\psi = -\arctan(v_y/v_x)` (course
        along the road, body rotated by the side slip, Fig. 1.26), with its
        derivative from eq. (1.14) (with :math:`\dot\beta = (\dot v_y - \beta
        a_x)/v_x` along a speed profile).
        """
        a, b = (np.asarray(m) for m in _matrices(vehicle, self.v_x))
        beta = self.v_y / self.v_x
        beta_dot = (a[..., 0, 0] * self.v_y + a[..., 0, 1] * self.r
                    + b[..., 0] * self.delta_wheel - beta * self.a_x) / self.v_x
        if self.roll is not None:  # gravity along the banked road plane
            beta_dot = beta_dot - GRAVITY * np.sin(self.roll) / self.v_x
        z = np.zeros_like(beta)
        return np.array([z, z, -np.arctan(beta), -beta_dot / (1.0 + beta**2)])

    def __repr__(self) -> str:
        return short_repr(self, "law", "v_x", "time", "delta", "preview_time")


def _matrices(vehicle: Vehicle, v_x: float):
    from .core.model import state_matrices

    return state_matrices(vehicle.params, v_x)


def steady_state_of_curvature(vehicle: Vehicle, v_x: float, kappa: float,
                              phi: float = 0.0) -> np.ndarray:
    r"""Steady state ``(v_y, r)`` of the model driving at curvature ``kappa`` [1/m].

    :math:`\delta = \kappa/S_\kappa`, :math:`v_y = S_y\delta`, :math:`r = v_x\kappa`;
    on a road rolled by ``phi`` [rad] the steer of
    :func:`lazyveh_ctrl.plant.steady_state_steer` and
    :math:`v_y = S_y\delta + S^\phi_y\sin\phi` (:func:`lazyveh_ctrl.plant.roll_gains`).
    At or above an oversteer car's critical speed there is none: the model
    starts at rest, :math:`v_y = r = 0` (the start of a run there,
    :meth:`lazyveh_ctrl.follow.RunSetup.initial_errors`).
    """
    if not below_critical(v_x, critical_speeds(vehicle.params)):
        return np.zeros(2)
    s = steady_state_gains(vehicle, v_x)
    if phi == 0.0:
        delta = kappa / s[4]
        return np.array([s[0] * delta, s[1] * delta])
    delta = float(steady_state_steer(vehicle, v_x, kappa, phi))
    g = roll_gains(vehicle, v_x) * math.sin(phi)
    return np.array([s[0] * delta + g[0], s[1] * delta + g[1]])


def feedforward(vehicle: Vehicle, road: Road, v_x, timepts, law: str = "static", *,
                lag: str = "path", substeps: int = 2,
                actuator: Actuator | None = None) -> FeedForward:
    r"""Feed-forward steer of a law on a road at constant speed.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model.
    road : Road
        The road; the reference point is at :math:`s = v_x t`, or at the
        profile's :math:`s(t)`, :math:`ds/dt = v_x(s)`.
    v_x : float or SpeedProfile
        Speed [m/s], or the speed along the road: then every law is
        scheduled on :math:`v_x(t)`, and the result carries :math:`v_x(t)`
        and :math:`a_x(t)` at ``timepts``.
    timepts : array_like
        Sample times [s]. Include the times where the law has kinks (road
        joins at :math:`t = s_j/v_x`, shifted by :math:`-\tau` for the
        preview law) to make the linear hold exact.
    law : {'static', 'preview', 'inverse'}
        See the module docstring.
    lag : {'path', 'yaw'}
        The preview lag (:func:`preview_time`).
    substeps : int
        Along a speed profile: the law is evaluated (the inverse integrated)
        on the stage grid of ``substeps`` RK4 steps per interval of
        ``timepts`` and its midpoints, the kernel's, and sampled at
        ``timepts``.
    actuator : Actuator, optional
        The actuator the law knows (its limits are ignored): the preview law
        looks ahead by :math:`\tau + T_d + \tau_s`, the inverse law is shifted
        by :math:`T_d` and passed through the inverse of the lag,
        :math:`\delta_{cmd}(t) = \delta(t + T_d) + \tau_s \dot\delta(t + T_d)`;
        the static law is the chapter's either way. At a constant speed or
        along a speed profile (see the Notes). Default, or an actuator without
        delay and lag: the ideal one.

    Returns
    -------
    FeedForward

    Notes
    -----
    Static law, eq. (1.40): :math:`\delta = \kappa(v_x t)/S_\kappa`; preview:
    :math:`\delta = \kappa(v_x (t + \tau))/S_\kappa`; inverse:
    :math:`\delta = P^{-1}(s)\,\kappa(v_x t)` with :math:`P` of
    :func:`path_curvature_tf`, integrated exactly for the piecewise-linear
    :math:`\kappa(v_x t)` (:func:`lazyveh_ctrl.core.closedloop.foh_response`)
    from its steady state at :math:`\kappa(0)`. On a banked road
    (:attr:`lazyveh_ctrl.roads.Road.banked`) the static and preview laws
    steer the steady state on the road rolled by :math:`\phi` where they read
    it, :math:`\delta = l\kappa + K l (v_x^2\kappa + g\sin\phi)`
    (:func:`lazyveh_ctrl.plant.steady_state_steer`), and the nominal
    :math:`v_y, r` take gravity along the road plane under the reference
    point (``roll``); the inverse law makes the model's own path curvature
    :math:`(\dot v_y + r v_x)/v_x^2` the road's, with the roll a known input;
    along a speed profile the same laws on :math:`v_x(t)` take the roll (the
    LPV response and inverse with :math:`g\sin\phi` at every stage); the
    inverse that knows an actuator, and every law that knows one along a
    speed profile, refuse a banked road. Along a speed profile:
    static :math:`\kappa(s(t))/S_\kappa(v_x(t))`; preview
    :math:`\kappa(s(t + \tau))/S_\kappa(v_x(t + \tau))` with :math:`\tau =
    \tau(v_x(t))`; inverse, the exact inverse of the LPV dynamics from
    :math:`\delta` to the path curvature :math:`(a_y - \beta a_x)/v_x^2`
    (:func:`lazyveh_ctrl.core.closedloop.lpv_response`); the nominal
    :math:`v_y, r` by RK4 on the LPV model under the steer held linearly
    between the samples, as the plant receives it; with a known actuator the
    preview law looks ahead by :math:`\tau(v_x(t)) + T_d + \tau_s` and the
    inverse law is the LPV inverse's steer :math:`\delta_w` read :math:`T_d`
    ahead through the lag's inverse, :math:`\delta_{cmd}(t) = \delta_w(t + T_d)
    + \tau_s\dot\delta_w(t + T_d)` (the rate by second-order differences on the
    stage grid; past the road's end the speed and the curvature are held). At a
    constant speed results are cached per
    ``(vehicle, road, v_x, timepts, law, lag, actuator)``; a call returns fresh arrays.

    Raises
    ------
    OptionError
        An unknown ``law`` or ``lag``.
    CriticalSpeedError
        The static or preview law at or above an oversteer car's critical
        speed, where there is no steady state (:func:`check_law_speed`).
    OptionError
        A banked road with the inverse law that knows an actuator, or with any
        law that knows one along a speed profile
        (:meth:`lazyveh_ctrl.roads.Road.check_flat`).
    """
    check_option("law", law, LAWS)
    check_option("lag", lag, LAGS)
    known = actuator if actuator is not None and (actuator.T_d > 0 or actuator.tau_s > 0) \
        else None
    known = None if known is None else known.without_limits()
    if isinstance(v_x, SpeedProfile):  # stage_times checks substeps
        return _profile_feedforward(vehicle, road, v_x, np.asarray(timepts, dtype=float),
                                    law, lag, substeps, known)
    v = check_speed(v_x, single=True)
    check_law_speed(vehicle, v, law)
    t = np.ascontiguousarray(timepts, dtype=float)
    ff = _feedforward_cached(vehicle, road, v, t.tobytes(), law, lag, known)
    # fresh arrays: the cached ones must not be changed by a caller
    return dataclasses.replace(ff, time=ff.time.copy(), delta=ff.delta.copy(),
                               kappa_ref=ff.kappa_ref.copy(), v_y=ff.v_y.copy(),
                               r=ff.r.copy(), wheel=None if ff.wheel is None
                               else ff.wheel.copy(), before=None if ff.before is None
                               else (ff.before[0].copy(), ff.before[1].copy()),
                               roll=None if ff.roll is None else ff.roll.copy())


def _profile_feedforward(vehicle: Vehicle, road: Road, profile: SpeedProfile, t: np.ndarray,
                         law: str, lag: str, substeps: int,
                         actuator: Actuator | None = None) -> FeedForward:
    # the law on the kernel's stage grid and its midpoints (RK4 reads every input at its own
    # stages), sampled at t; the nominal response to that steer held linearly between the
    # samples, as the plant receives it (through the known actuator)
    m = int(substeps)
    tq = stage_times(stage_times(t, m), 1)
    end = float(profile.time(road.length))
    tq = np.minimum(tq, end)
    s_q = np.minimum(profile.arc_length(tq), road.length)
    v_q = np.asarray(profile(s_q), dtype=float)
    kappa_q = np.asarray(road.curvature(s_q), dtype=float)
    a_q = np.asarray(profile.acceleration(s_q), dtype=float)
    roll_q = gr_q = None
    if road.banked:  # the road under the reference point rolls (every stage)
        if actuator is not None:
            road.check_flat("a law that knows an actuator along a speed profile",
                            takes=_BANKED_LAWS)
        roll_q = np.asarray(road.roll(s_q), dtype=float)
        gr_q = GRAVITY * np.sin(roll_q)
    x0 = steady_state_of_curvature(vehicle, float(v_q[0]), float(kappa_q[0]),
                                   0.0 if roll_q is None else float(roll_q[0]))
    tau = preview_time(vehicle, v_q, lag) if law == "preview" else np.zeros_like(tq)
    if law == "preview" and actuator is not None:
        tau = tau + actuator.total_lag  # the loop's whole lag
    every = 4 * m  # t = tq[::4 m]
    before = None
    if law == "inverse" and actuator is None:
        # the exact inverse of the LPV path-curvature dynamics along v_x(t)
        _, _, delta = lpv_response(vehicle.params, tq, v_q, x0, path_curvature=kappa_q,
                                   a_x=a_q, gravity_roll=gr_q)
        delta, kappa_ref = delta[::every // 2], kappa_q[::every]
    elif law == "inverse":
        delta, kappa_ref, before = _profile_inverse_ahead(vehicle, road, profile, t, m, end,
                                                          x0, actuator)
    else:
        # read the road where the reference point will be a lag later (held past the end)
        s_ahead = np.minimum(profile.arc_length(np.minimum(tq + tau, end)), road.length)
        k_ahead = np.asarray(road.curvature(s_ahead), dtype=float)
        if road.banked:  # the steady state on the road rolled where the law reads it
            d_q = steady_state_steer(vehicle, np.asarray(profile(s_ahead)), k_ahead,
                                     road.roll(s_ahead))
        else:
            d_q = k_ahead / steady_state_gains(vehicle, np.asarray(profile(s_ahead)), "kappa")
        delta, kappa_ref = d_q[::every], k_ahead[::every]
        if law == "preview" and actuator is not None:
            # before the run, at tq - tau(0) in [-tau(0), 0]: the road at the lookahead, where
            # the reference point is at tq in [0, tau(0)] (as at a constant speed)
            lead = tq <= tau[0]
            ahead = kappa_q[lead] / steady_state_gains(vehicle, v_q[lead], "kappa")
            before = (tq[lead] - tau[0], ahead)
            if before[0][-1] < 0.0:
                before = (np.append(before[0], 0.0), np.append(before[1], delta[0]))
    wheel = None
    if actuator is not None:
        wheel = _known_wheel(actuator, t, delta, before)
    v_y, r, _ = lpv_response(vehicle.params, tq, v_q, x0,
                             delta=np.interp(tq, t, delta if wheel is None else wheel),
                             gravity_roll=gr_q)
    return FeedForward(law, v_q[::every].copy(), t.copy(), delta.copy(), kappa_ref.copy(),
                       v_y[::every // 2].copy(), r[::every // 2].copy(),
                       tau[::every].copy() if law == "preview" else 0.0, a_q[::every].copy(),
                       actuator=actuator, wheel=wheel, before=before,
                       roll=None if roll_q is None else roll_q[::every].copy())


def _profile_inverse_ahead(vehicle: Vehicle, road: Road, profile: SpeedProfile, t: np.ndarray,
                           m: int, end: float, x0, actuator: Actuator):
    """The LPV inverse's steer read ``T_d`` ahead through the lag's inverse, at ``t``.

    Returns the command at ``t`` [rad], the curvature it steers for (``T_d``
    ahead) [1/m] and the command before the run (``FeedForward.before``).
    """
    t_d = actuator.T_d
    h = float(t[-1] - t[-2])
    # the grid T_d past the end, the speed and the curvature held there (a_x = 0)
    extra = np.arange(1, math.ceil(t_d / h - 1e-9) + 2) * h if t_d > 0 else np.array([h])
    t_ext = np.concatenate([t, t[-1] + extra])
    tq = stage_times(stage_times(t_ext, m), 1)
    past = tq > end
    tq_in = np.minimum(tq, end)
    s_q = np.minimum(profile.arc_length(tq_in), road.length)
    v_q = np.asarray(profile(s_q), dtype=float)
    kappa_q = np.asarray(road.curvature(s_q), dtype=float)
    a_q = np.where(past, 0.0, np.asarray(profile.acceleration(s_q), dtype=float))
    _, _, d_w = lpv_response(vehicle.params, tq, v_q, x0, path_curvature=kappa_q, a_x=a_q)
    g = tq[::2]  # lpv_response's steer is on the stage grid
    cmd = d_w + actuator.tau_s * np.gradient(d_w, g) if actuator.tau_s > 0 else d_w
    delta = np.interp(t + t_d, g, cmd)
    kappa_ref = np.interp(t + t_d, tq, kappa_q)
    # before the run: the steady steer, then (from -T_d) the steer T_d ahead
    early = g <= t_d
    steady = float(d_w[0])
    before = (np.append(g[early][0] - t_d - 1e-9, g[early] - t_d),
              np.append(steady, cmd[early]))
    return delta, kappa_ref, before


def _known_wheel(actuator: Actuator, t: np.ndarray, delta: np.ndarray, before) -> np.ndarray:
    """The wheel steer the known actuator makes of the command ``delta`` at ``t`` [rad].

    Delayed (the command before the run from ``before``, else the first one held),
    then lagged from rest at the command long before the run; exact for the
    command linear between the samples.
    """
    if before is None:
        before = (np.array([-1e-9, 0.0]), np.array([delta[0], delta[0]]))
    wheel = np.interp(t - actuator.T_d, np.concatenate([before[0][:-1], t]),
                      np.concatenate([before[1][:-1], delta]))
    if actuator.tau_s > 0:
        k = 1.0 / actuator.tau_s
        wheel = foh_response([[-k]], [[k]], [[1.0]], [[0.0]], t, wheel[None],
                             before[1][:1])[1][0]
    return wheel


def clear_caches() -> None:
    """Forget the cached gain schedules and feed-forward histories.

    :func:`lqr_schedule` and :func:`feedforward` compute each result once per
    input; a benchmark that times the nominal setup of a run clears them first.
    """
    _lqr_schedule_cached.cache_clear()
    _feedforward_cached.cache_clear()


@functools.lru_cache(maxsize=32)
def _feedforward_cached(vehicle: Vehicle, road: Road, v: float, t_bytes: bytes, law: str,
                        lag: str, actuator: Actuator | None = None) -> FeedForward:
    # a pure function of hashable inputs (frozen Vehicle, Road and Actuator, the grid's bytes)
    t = np.frombuffer(t_bytes, dtype=float).copy()
    t_d = 0.0 if actuator is None else actuator.T_d
    tau = preview_time(vehicle, v, lag) if law == "preview" else 0.0
    if law == "preview" and actuator is not None:
        tau += actuator.total_lag  # the loop's whole lag
    if law == "inverse" and road.banked:
        if actuator is not None:
            road.check_flat("the inverse law that knows an actuator", takes=_BANKED_LAWS)
        delta, kappa = _banked_inverse(vehicle, road, v, t)
        before = (np.array([-1e-9, 0.0]), np.array([delta[0], delta[0]]))
    elif law == "inverse" and not below_critical(v, critical_speeds(vehicle.params)):
        # above the critical speed the inverse's own state from rest (the actuator's delay
        # and lag are not compensated there)
        kappa = np.asarray(road.curvature(np.clip(v * t, 0.0, road.length)), dtype=float)
        return _unstable_inverse(vehicle, v, t, kappa)
    elif law == "inverse":
        inv = inverse_system(vehicle, v)
        # the exact inverse from the steady state of the initial curvature, on the grid and
        # T_d later (the law that knows the delay steers T_d ahead: its steer at t reaches
        # the wheel at t + T_d)
        grid = t
        if t_d > 0:  # times that round apart by less than 1 ns are one time
            grid = np.union1d(t, t + t_d)
            grid = grid[np.concatenate([[True], np.diff(grid) > 1e-9])]
        k_g = np.asarray(road.curvature(np.clip(v * grid, 0.0, road.length)), dtype=float)
        x0 = -np.linalg.solve(inv.A, inv.B[:, 0] * k_g[0])
        xi, d_g = foh_response(inv.A, inv.B, inv.C, inv.D, grid, k_g[None], x0)
        d_g = d_g[0]
        if actuator is not None and actuator.tau_s > 0:
            # through the inverse of the lag, tau_s s + 1: the steer's rate from the inverse's
            # state equation, the curvature's on the interval after each sample
            slope = np.diff(k_g) / np.diff(grid)
            k_dot = np.append(slope, slope[-1:])
            rate = (inv.C @ (inv.A @ xi + inv.B @ k_g[None]))[0] + inv.D[0, 0] * k_dot
            d_g = d_g + actuator.tau_s * rate
        steady = float(d_g[0]) if actuator is None or actuator.tau_s == 0 else float(
            (inv.C @ xi[:, :1] + inv.D * k_g[0])[0, 0])
        delta = np.interp(t + t_d, grid, d_g)
        kappa = np.interp(t + t_d, grid, k_g)
        # before the run: the steady steer, then (from -T_d) the steer T_d ahead, through
        # the inverse of the lag from its first sample on
        early = grid <= t_d
        before = (np.append(grid[early][0] - t_d - 1e-9, grid[early] - t_d),
                  np.append(steady, d_g[early]))
    else:
        # the road's curvature is not known past its end: the last one is held there
        def law_at(s):  # the steady state on the road rolled where the law reads it
            k = np.asarray(road.curvature(s), dtype=float)
            return (steady_state_steer(vehicle, v, k, road.roll(s)) if road.banked
                    else k / curvature_gain(vehicle, v)), k

        delta, kappa = law_at(np.clip(v * (t + tau), 0.0, road.length))
        # before the run, at t - tau in [-tau, 0]: the road read at the lookahead, which is
        # where the reference point is at t in [0, tau] (and its start before -tau)
        lead = t <= tau
        before = (t[lead] - tau, law_at(np.clip(v * t[lead], 0.0, road.length))[0])
        if before[0][-1] < 0.0:
            before = (np.append(before[0], 0.0), np.append(before[1], delta[0]))
    # the wheel steer of the known actuator (delayed, then lagged from rest), which the
    # model's nominal response follows
    wheel = None if actuator is None else _known_wheel(actuator, t, delta, before)
    a, b = _matrices(vehicle, v)
    roll = None
    if road.banked:
        # the road under the reference point rolls: gravity along its plane drives the
        # model too (sin(phi) linear between the samples, as the steer)
        roll = np.asarray(road.roll(v * t), dtype=float)
        x0 = steady_state_of_curvature(vehicle, v, float(road.curvature(0.0)), float(roll[0]))
        drive = np.vstack([delta if wheel is None else wheel, np.sin(roll)])
        states, _ = foh_response(a, np.column_stack([b, [-GRAVITY, 0.0]]), np.eye(2),
                                 np.zeros((2, 2)), t, drive, x0)
    else:
        x0 = steady_state_of_curvature(vehicle, v, float(road.curvature(0.0)))
        drive = delta if wheel is None else wheel
        states, _ = foh_response(a, b[:, None], np.eye(2), np.zeros((2, 1)), t, drive[None],
                                 x0)
    return FeedForward(law, v, t, delta, kappa, states[0], states[1], tau, actuator=actuator,
                       wheel=wheel, before=before, roll=roll)


def _banked_inverse(vehicle: Vehicle, road: Road, v: float, t: np.ndarray):
    r"""The inverse law on a banked road: the steer whose path curvature is the road's.

    In the plant's coordinates (as :func:`_unstable_inverse`), with the roll a
    known input: the car's own path curvature is :math:`\kappa_p = (\dot v_y +
    r v_x)/v_x^2 = C x + D\delta - (g/v_x^2)\sin\phi` (``C, D`` of the tires'
    :math:`a_y/v_x^2`, eq. 1.69), so :math:`\delta = (\kappa - C x +
    (g/v_x^2)\sin\phi)/D` and :math:`\dot x = (A - BC/D) x + (B/D)\kappa +
    (B g/(v_x^2 D) + E)\sin\phi`, :math:`E = (-g, 0)`, both inputs linear
    between the samples. It starts from the steady turn on the rolled road at
    :math:`(\kappa(0), \phi(0))` (its own equilibrium), at rest at or above an
    oversteer model's critical speed. Returns the steer [rad] and the curvature
    [1/m] at ``t``.
    """
    a, b = _matrices(vehicle, v)
    p = vehicle.params
    c = np.array([lateral_acceleration(p, v, 1.0, 0.0, 0.0),
                  lateral_acceleration(p, v, 0.0, 1.0, 0.0)]) / v**2
    d = float(lateral_acceleration(p, v, 0.0, 0.0, 1.0)) / v**2
    g = GRAVITY / v**2
    kappa = np.asarray(road.curvature(np.clip(v * t, 0.0, road.length)), dtype=float)
    phi = np.asarray(road.roll(v * t), dtype=float)
    x0 = steady_state_of_curvature(vehicle, v, float(kappa[0]), float(phi[0]))
    b_i = np.column_stack([b / d, b * (g / d) + np.array([-GRAVITY, 0.0])])
    _, delta = foh_response(a - np.outer(b, c) / d, b_i, -c[None, :] / d,
                            np.array([[1.0 / d, g / d]]), t, np.vstack([kappa, np.sin(phi)]),
                            x0)
    return delta[0], kappa


def _unstable_inverse(vehicle: Vehicle, v: float, t: np.ndarray, kappa: np.ndarray
                      ) -> FeedForward:
    r"""The inverse law on a model at or above its critical speed: steer and nominal, from rest.

    The model is unstable there, so its response to the steer held between
    the samples grows at its unstable pole from the hold's own error (below
    :math:`v_c` that response is the nominal). The inverse in the plant's
    coordinates, :math:`\dot x = (A - B C/D) x + (B/D)\kappa`, :math:`\delta =
    (\kappa - C x)/D` with :math:`\kappa_p = C x + D\delta = a_y/v_x^2`,
    carries the model's states itself: ``x`` is the motion whose path
    curvature is :math:`\kappa` exactly, and its poles are the zeros of
    :math:`P` (stable: :func:`inverse_system`). It starts at rest, as the
    plants do (no steady state), so :math:`\delta(0) = \kappa(0)/D`.
    """
    a, b = _matrices(vehicle, v)
    p = vehicle.params
    c = np.array([lateral_acceleration(p, v, 1.0, 0.0, 0.0),
                  lateral_acceleration(p, v, 0.0, 1.0, 0.0)]) / v**2
    d = float(lateral_acceleration(p, v, 0.0, 0.0, 1.0)) / v**2
    states, delta = foh_response(a - np.outer(b, c) / d, b[:, None] / d, -c[None, :] / d,
                                 np.array([[1.0 / d]]), t, kappa[None], np.zeros(2))
    return FeedForward("inverse", v, t, delta[0], kappa, states[0], states[1], 0.0)


# -- feedback ---------------------------------------------------------------
def path_error_model(vehicle: Vehicle, v_x, *, v_x_state: bool = False,
                     road_input: bool = False) -> ct.StateSpace:
    r"""Linear path-error model of the bicycle at one speed (Rajamani form).

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float
        Speed [m/s].
    v_x_state : bool
        Append a constant state ``v_x`` (:math:`\dot v_x = 0`), so that a
        gain-scheduled controller of :func:`control.create_statefbk_iosystem`
        can schedule on it.
    road_input : bool
        Append the exogenous input ``r_des`` [rad/s], the yaw rate
        :math:`v_x\kappa` of the road. Without it the steer is the only
        input, so python-control's designs apply as they are
        (``ct.lqr(E, Q, R)`` with a 1 x 1 ``R``); with it, ``E[:, 'delta']``
        is the steer's system.

    Returns
    -------
    control.StateSpace
        States and outputs :data:`ERROR_STATES` (``e_y`` [m], ``e_y_dot``
        [m/s], ``e_psi`` [rad], ``e_psi_dot`` [rad/s]); inputs ``delta`` [rad]
        (and ``r_des`` [rad/s] if ``road_input``).

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> from lazyveh_ctrl import Vehicle, steering
    >>> car = Vehicle.from_preset("chapter")
    >>> E = steering.path_error_model(car, 20.0)
    >>> K, _, _ = ct.lqr(E, np.diag([2500.0, 25.0, 2500.0, 25.0]), 1e4)
    >>> np.allclose(K, steering.lqr_gain(car, 20.0))
    True

    Notes
    -----
    With :math:`v_y = \dot e_y - v_x e_\psi` and :math:`r = \dot e_\psi + r_{des}`
    substituted in eq. (1.14), for constant :math:`r_{des}`,

    .. math::

        \ddot e_y = A_{11}\dot e_y - A_{11} v_x e_\psi + (A_{12} + v_x)\dot e_\psi
        + A_{12} r_{des} + B_1\delta

        \ddot e_\psi = A_{21}\dot e_y - A_{21} v_x e_\psi + A_{22}\dot e_\psi
        + A_{22} r_{des} + B_2\delta

    which is Rajamani's eq. (2.45) with :math:`2C_{\alpha f} = C_{\alpha 1}`.
    """
    v = check_speed(v_x, single=True)
    a, b = _matrices(vehicle, v)
    ae = np.zeros((4, 4))
    ae[0, 1] = 1.0
    ae[2, 3] = 1.0
    ae[1] = [0.0, a[0, 0], -a[0, 0] * v, a[0, 1] + v]
    ae[3] = [0.0, a[1, 0], -a[1, 0] * v, a[1, 1]]
    be = np.zeros((4, 2))
    be[1] = [b[0], a[0, 1]]
    be[3] = [b[1], a[1, 1]]
    inputs = ["delta", "r_des"] if road_input else ["delta"]
    be = be[:, :len(inputs)]
    states = list(ERROR_STATES)
    if v_x_state:
        ae = np.pad(ae, ((0, 1), (0, 1)))
        be = np.pad(be, ((0, 1), (0, 0)))
        states.append("v_x")
    return ct.ss(ae, be, np.eye(len(states)), np.zeros((len(states), len(inputs))),
                 inputs=inputs, states=states, outputs=states,
                 name=f"path_errors_vx_{v:g}".replace(".", "p"))


def _has_dynamics(actuator) -> bool:
    return actuator is not None and (actuator.T_d > 0 or actuator.tau_s > 0)


def actuator_error_model(vehicle: Vehicle, v_x, actuator: Actuator,
                         pade_order: int = DESIGN_PADE_ORDER) -> ct.StateSpace:
    r"""The path-error model driven through the actuator's linear part (the LQR's design model).

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float
        Speed [m/s].
    actuator : Actuator
        The steering system (its limits are ignored): the delay as
        :func:`control.pade` of ``pade_order``, then the lag.
    pade_order : int
        1 to 10.

    Returns
    -------
    control.StateSpace
        Input ``delta_cmd`` [rad]; states and outputs :data:`ERROR_STATES`
        then the actuator's (``pade[i]``, ``delta``, those of
        :func:`lazyveh_ctrl.actuator.linear_system`):
        :math:`\dot e = A_e e + B_e\,\delta`, :math:`\delta = C_a x_a + D_a
        \delta_{cmd}`, :math:`\dot x_a = A_a x_a + B_a\delta_{cmd}`.
    """
    err = path_error_model(vehicle, v_x)
    act = linear_system(actuator.without_limits(), check_pade_order(pade_order))
    n, m = err.nstates, act.nstates
    a = np.block([[err.A, err.B @ act.C], [np.zeros((m, n)), act.A]])
    b = np.vstack([err.B @ act.D, act.B])
    states = list(ERROR_STATES) + list(act.state_labels)
    return ct.ss(a, b, np.eye(n + m), np.zeros((n + m, 1)), inputs=["delta_cmd"],
                 states=states, outputs=states, name=f"{err.name}_actuator")


_BRYSON_UNITS = {"e_y": "m", "e_y_dot": "m/s", "e_psi": "rad", "e_psi_dot": "rad/s",
                 "delta": "rad"}


def check_bryson(bryson) -> dict:
    """Validate Bryson's-rule bounds and return :data:`BRYSON` updated by them.

    The one check of ``bryson=`` (the LQR designs and :class:`~lazyveh_ctrl.FollowOptions`).

    Parameters
    ----------
    bryson : mapping or None
        Bounds overriding :data:`BRYSON`, keys among its keys, each finite
        and > 0 in the unit of its error state (m, m/s, rad, rad/s; ``delta``
        in rad).

    Returns
    -------
    dict
        All five bounds.

    Raises
    ------
    TypeError
        ``bryson`` not a mapping.
    OptionError
        An unknown key or a bound that is not finite and > 0.
    """
    lim = dict(BRYSON)
    if bryson is not None:
        if not isinstance(bryson, Mapping):
            raise TypeError(f"bryson must be a dict, got {type(bryson).__name__}")
        for key in bryson:
            check_option("bryson key", key, tuple(BRYSON))
        lim.update(bryson)
    for k, val in lim.items():
        ok = not isinstance(val, bool) and isinstance(val, int | float | np.integer | np.floating)
        if not (ok and math.isfinite(val) and val > 0):
            raise OptionError(f"bryson[{k!r}] must be finite and > 0 {_BRYSON_UNITS[k]}, "
                              f"got {val!r}")
    return lim


def _weights(bryson):
    lim = check_bryson(bryson)
    q = np.diag([1.0 / lim[k] ** 2 for k in ERROR_STATES])
    return q, np.array([[1.0 / lim["delta"] ** 2]])


def lqr_gain(vehicle: Vehicle, v_x, *, bryson: dict | None = None,
             actuator: Actuator | None = None,
             pade_order: int = DESIGN_PADE_ORDER, integral: bool = False) -> np.ndarray:
    r"""LQR gain on the path errors at one speed, by :func:`control.lqr`.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model.
    v_x : float
        Speed [m/s].
    bryson : dict, optional
        Bryson's-rule bounds overriding :data:`BRYSON`: keys ``e_y``
        [m], ``e_y_dot`` [m/s], ``e_psi`` [rad], ``e_psi_dot`` [rad/s],
        ``delta`` [rad]; :math:`Q = \mathrm{diag}(1/e_{max}^2)`,
        :math:`R = 1/\delta_{max}^2`.
    actuator : Actuator, optional
        Design on the plant with the actuator (:func:`actuator_error_model`:
        the lag as a state, the delay as a Pade state of ``pade_order``),
        the actuator's states unweighted in :math:`Q`. Default, or an
        actuator without delay and lag: the path errors alone.
    pade_order : int
        Order of the delay's Pade approximant in the design model, 1 to 10.
    integral : bool
        Add integral action: the state :math:`\int e_y\,dt` [m s] last,
        weighted by Bryson's bound ``bryson["e_y"]`` x :data:`INTEGRAL_TIME`.
        A model error (a worn car) steers the arcs off by a steady offset that
        a static feedback on the path errors leaves standing; the integral
        removes it.

    Returns
    -------
    ndarray, shape (1, 4), (1, 4 + m) or with ``integral`` one more
        :math:`K` with :math:`\delta_{fb} = -K e`, units rad/m, rad s/m,
        rad/rad, rad s/rad: ``ct.lqr(path_error_model(vehicle, v_x), Q, R)[0]``;
        with the actuator, its ``m`` states' gains follow (the controller's
        model of the actuator, driven by the feedback steer).

    Raises
    ------
    OptionError
        An unknown ``bryson`` key, or a bound that is not finite and > 0.
    """
    q, r = _weights(bryson)
    if not _has_dynamics(actuator) and not integral:
        k, _, _ = ct.lqr(path_error_model(vehicle, v_x), q, r)
        return np.asarray(k, dtype=float)
    model = (actuator_error_model(vehicle, v_x, actuator, pade_order)
             if _has_dynamics(actuator) else path_error_model(vehicle, v_x))
    m = model.nstates - q.shape[0]
    a, b, q = model.A, model.B, np.pad(q, ((0, m), (0, m)))
    if integral:
        n = a.shape[0]
        a = np.block([[a, np.zeros((n, 1))], [np.eye(1, n + 1)[:, :n], np.zeros((1, 1))]])
        b = np.vstack([b, [[0.0]]])
        q = np.pad(q, ((0, 1), (0, 1)))
        q[n, n] = 1.0 / (check_bryson(bryson)["e_y"] * INTEGRAL_TIME) ** 2
    k, _, _ = ct.lqr(a, b, q, r)
    return np.asarray(k, dtype=float)


def anti_windup(vehicle: Vehicle, v_x, gain, *, bryson: dict | None = None,
                tau_s: float = 0.0, T_d: float = 0.0):
    r"""The model-recovery anti-windup of an LQR on a limited actuator (Zaccarian and Teel).

    A limited actuator (a steer lock, a rate limit) delivers :math:`\delta \ne
    \delta_{cmd}`; a static feedback that keeps steering on the path errors
    this caused winds its command far past what the wheel reaches (the
    ``lane-change`` road at 15 m/s with a 5 deg/s rate limit: 855 deg, and
    the car leaves the road). The compensator is a copy of the path-error
    model (:func:`path_error_model`) driven by what the limits took,
    :math:`\dot x_w = A_e x_w + B_e(\delta - \delta_{cmd}) - B_e K_{aw} x_w`:
    the LQR steers on :math:`e - x_w` (the errors of the loop the limits would
    not have touched) and the low-gain :math:`K_{aw}` brings :math:`x_w` back,
    :math:`\delta_{cmd} = \delta_{ff} - K(e - x_w) - K_{aw} x_w`. Off the
    limits :math:`x_w = 0` and the law is the LQR's, to the bit. The fast
    kernel runs it, at a constant speed and along a speed profile.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model.
    v_x : float or array_like, shape (n_f,)
        Speed [m/s]; or the speeds at the stages of a run along a speed
        profile: then :math:`K_{aw}` is scheduled as the LQR's gains are (the
        LQR at :data:`SCHEDULE_V_X`, linear between), :math:`A(v_x)` is the
        path-error model's at every stage, and ``A``, ``K_aw - K`` and
        ``K_aw`` are returned per stage.
    gain : array_like, shape (4,) or (n_f, 4)
        The LQR gain :math:`K` on :data:`ERROR_STATES` (at every stage).
    bryson : dict, optional
        The LQR's Bryson bounds (:func:`lqr_gain`); :math:`K_{aw}` is the LQR
        of the same :math:`Q` with the steer bound scaled by
        :data:`WINDUP_STEER_BOUND` (a low-gain design: the slower the
        compensator's loop, the less it asks of the saturated actuator).
    tau_s : float
        The actuator's lag [s] (0: none). With a lag the limits take from the
        lag's rate: the compensator copies the path errors and the lag (five
        states, the lag's last), driven on the lag's row by the rate the limits
        took, and the LQR (on the path errors) sees :math:`e - x_w`.
    T_d : float
        The actuator's delay [s] (0: none): the compensator's own command
        reaches its copy :math:`T_d` late, as the real command does; a fifth
        ``B`` is returned and ``A`` is the open loop's.

    Returns
    -------
    tuple of ndarray
        ``(A - B K_aw, E, K_aw - K, K_aw)``, shapes (n, n), (n,), (n,), (n,),
        n = 4 (5 with a lag): the ``windup`` of
        :func:`lazyveh_ctrl.core.closedloop.actuator_stages`. With a design
        that knows the lag, its model of the actuator keeps running on the
        LQR's own output (the loop without limits); ``K`` is its gain on the
        path errors.
    """
    lim = check_bryson(bryson)
    lim["delta"] = lim["delta"] * WINDUP_STEER_BOUND
    if np.ndim(v_x):
        return _anti_windup_stages(vehicle, np.asarray(v_x, dtype=float), gain, lim,
                                   float(tau_s), float(T_d))
    a, b, q, r, k, e = _windup_model(vehicle, v_x, gain, lim, tau_s)
    k_aw = np.asarray(ct.lqr(a, b, q, r)[0], dtype=float)[0]
    if T_d > 0:
        return a, e, k_aw - k, k_aw, b[:, 0].copy()
    return a - np.outer(b[:, 0], k_aw), e, k_aw - k, k_aw


def _windup_model(vehicle: Vehicle, v_x, gain, lim: dict, tau_s: float):
    """The compensator's copy of the plant at one speed: ``A, B, Q, R``, the LQR's K, ``B_w``."""
    q, r = _weights(lim)
    err = path_error_model(vehicle, v_x)
    a, b = err.A, np.asarray(err.B, dtype=float)
    k = np.asarray(gain, dtype=float)[:4]
    e = b[:, 0].copy()
    if tau_s > 0:
        a = np.block([[a, b], [np.zeros((1, 4)), -np.ones((1, 1)) / tau_s]])
        b = np.vstack([np.zeros((4, 1)), [[1.0 / tau_s]]])
        q, k, e = np.pad(q, ((0, 1), (0, 1))), np.append(k, 0.0), np.eye(1, 5, 4)[0]
    return a, b, q, r, k, e


@functools.lru_cache(maxsize=16)
def _windup_schedule(vehicle: Vehicle, lim: tuple, tau_s: float) -> np.ndarray:
    # K_aw at the scheduling speeds: a pure function of frozen inputs
    out = []
    for v in SCHEDULE_V_X:
        a, b, q, r, _, _ = _windup_model(vehicle, v, np.zeros(4), dict(lim), tau_s)
        out.append(np.asarray(ct.lqr(a, b, q, r)[0], dtype=float)[0])
    return np.array(out)


def _anti_windup_stages(vehicle: Vehicle, v: np.ndarray, gain, lim: dict, tau_s: float,
                        T_d: float):
    """:func:`anti_windup` at every stage of a speed profile (``v`` [m/s], gains (n_f, 4))."""
    pts = np.array(SCHEDULE_V_X)
    k_pts = _windup_schedule(vehicle, tuple(sorted(lim.items())), tau_s)
    vc = np.clip(v, pts[0], pts[-1])
    k_aw = np.stack([np.interp(vc, pts, col) for col in k_pts.T], axis=-1)
    # the path-error model's A(v_x) at every stage (path_error_model's, vectorised)
    a2, b2 = _matrices(vehicle, v)
    a = np.zeros((v.size, 4, 4))
    a[:, 0, 1] = a[:, 2, 3] = 1.0
    a[:, 1, 1], a[:, 1, 2], a[:, 1, 3] = a2[:, 0, 0], -a2[:, 0, 0] * v, a2[:, 0, 1] + v
    a[:, 3, 1], a[:, 3, 2], a[:, 3, 3] = a2[:, 1, 0], -a2[:, 1, 0] * v, a2[:, 1, 1]
    b = np.array([0.0, b2[0, 0], 0.0, b2[0, 1]])  # B does not depend on the speed
    k = np.asarray(gain, dtype=float)[:, :4]
    e = b.copy()
    if tau_s > 0:
        a = np.concatenate([np.concatenate([a, np.broadcast_to(b[:, None], (v.size, 4, 1))],
                                           axis=2),
                            np.broadcast_to(np.append(np.zeros(4), -1.0 / tau_s),
                                            (v.size, 1, 5))], axis=1)
        b = np.append(np.zeros(4), 1.0 / tau_s)
        k, e = np.pad(k, ((0, 0), (0, 1))), np.eye(1, 5, 4)[0]
    if T_d > 0:
        return a, e, k_aw - k, k_aw, b
    return a - b[None, :, None] * k_aw[:, None, :], e, k_aw - k, k_aw


@dataclasses.dataclass(frozen=True)
class LQRDesign:
    r"""A gain schedule of path-error LQR gains over speed.

    Attributes
    ----------
    gains : ndarray, shape (n, 4) or (n, 4 + m)
        Gains at the scheduling speeds (:data:`ERROR_STATES` order, then the
        ``m`` states of the actuator's model when designed with one).
    points : ndarray, shape (n,)
        Scheduling speeds [m/s].
    bryson : dict
        The Bryson's-rule bounds used (:data:`BRYSON` updated by ``bryson=``).
    actuator : Actuator or None
        The actuator the design knows (:func:`actuator_error_model`), or None.
    pade_order : int
        The Pade order of its delay in the design model.
    integral : bool
        Whether the last gain is on :math:`\int e_y\,dt` (integral action,
        :func:`lqr_gain`).
    """

    gains: np.ndarray
    points: np.ndarray
    bryson: dict
    actuator: Actuator | None = None
    pade_order: int = DESIGN_PADE_ORDER
    integral: bool = False

    @property
    def model_states(self) -> int:
        """How many states of the actuator's model the gains feed back (0: none)."""
        return int(self.gains.shape[1]) - len(ERROR_STATES) - int(self.integral)

    def refuse_integral(self, what: str) -> None:
        """Raise :class:`OptionError` for a design with integral action where ``what`` has none.

        The fast closed-loop kernel (at a constant speed and along a speed profile)
        and the margins carry the integral; ``what`` does not.
        """
        if self.integral:
            raise OptionError(f"a design with integral action (integral=True): {what} runs "
                              "the LQR on the path errors without it; run it on engine "
                              "'fast'")

    def actuator_model(self) -> ct.StateSpace | None:
        """The controller's model of the actuator (:func:`~lazyveh_ctrl.actuator.linear_system`).

        None for a design on the path errors alone.
        """
        if not self.model_states:
            return None
        return linear_system(self.actuator.without_limits(), self.pade_order,
                             name="actuator_model")

    @property
    def schedule(self) -> tuple[list[np.ndarray], np.ndarray]:
        """``(gains, points)`` in python-control's ``gainsched`` format (1 x 5 gains, v_x last)."""
        self._path_errors_only("schedule")
        return [np.append(k, 0.0)[None, :] for k in self.gains], self.points.copy()

    def gain(self, v_x) -> np.ndarray:
        """Gain at speed(s) ``v_x`` [m/s], linear between points, constant outside.

        The interpolation of python-control's ``gainsched`` in one scheduling
        variable (:func:`control.create_statefbk_iosystem`). Shape (4,) for
        one speed, ``np.shape(v_x) + (4,)`` for an array (the schedule along
        a speed profile).
        """
        if np.ndim(v_x) == 0:
            v = float(np.clip(check_speed(v_x, single=True), self.points[0], self.points[-1]))
            return np.array([np.interp(v, self.points, col) for col in self.gains.T])
        v = np.clip(check_speed(v_x), self.points[0], self.points[-1])
        return np.stack([np.interp(v, self.points, col) for col in self.gains.T], axis=-1)

    def _path_errors_only(self, what: str) -> None:
        self.refuse_integral(what)
        if self.model_states:
            raise OptionError(f"design with the actuator's {self.model_states} model states: "
                              f"{what} takes a design on the path errors alone (actuator=None)")

    def __repr__(self) -> str:
        return short_repr(self, "points", "gains", "bryson")


def lqr_schedule(vehicle: Vehicle, v_x=SCHEDULE_V_X, *, bryson: dict | None = None,
                 actuator: Actuator | None = None,
                 pade_order: int = DESIGN_PADE_ORDER, integral: bool = False) -> LQRDesign:
    """LQR gains of :func:`lqr_gain` on a grid of speeds (the gain schedule).

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model.
    v_x : array_like
        Increasing scheduling speeds [m/s] (default :data:`SCHEDULE_V_X`, 4 to
        40 m/s every 2 m/s).
    bryson : dict, optional
        See :func:`lqr_gain`.
    actuator : Actuator, optional
        Design on the plant with this actuator (:func:`lqr_gain`); an
        actuator without delay and lag designs on the path errors alone.
    pade_order : int
        The design model's Pade order of the delay, 1 to 10.
    integral : bool
        Integral action on the cross-track error (:func:`lqr_gain`).

    Returns
    -------
    LQRDesign
        A fresh copy of a design cached per ``(vehicle, v_x, bryson, actuator)``
        (all hashable: :class:`Vehicle` is a frozen dataclass), so repeated
        runs with the same controller model solve the Riccati equations once.

    Raises
    ------
    OperatingPointError
        Fewer than two speeds, speeds not increasing, or a bad speed.
    OptionError
        A bad ``bryson`` key or value.
    """
    pts = np.asarray([check_speed(v, single=True) for v in np.atleast_1d(v_x)])
    if pts.size < 2 or np.any(np.diff(pts) <= 0):
        raise OperatingPointError(f"v_x must hold >= 2 increasing speeds in m/s, got "
                                  f"{pts.tolist()}")
    _weights(bryson)  # validate before the cache sees the key
    if actuator is not None and not isinstance(actuator, Actuator):
        raise TypeError(f"actuator must be an Actuator or None, got {type(actuator).__name__}")
    order = check_pade_order(pade_order)
    known = actuator.without_limits() if _has_dynamics(actuator) else None
    if not isinstance(integral, bool):
        raise TypeError(f"integral must be a bool, got {type(integral).__name__}")
    design = _lqr_schedule_cached(vehicle, tuple(pts.tolist()),
                                  tuple(sorted((bryson or {}).items())), known, order, integral)
    # a fresh copy: the cached arrays must not be changed by a caller
    return dataclasses.replace(design, gains=design.gains.copy(), points=design.points.copy(),
                               bryson=dict(design.bryson))


@functools.lru_cache(maxsize=64)
def _lqr_schedule_cached(vehicle: Vehicle, v_x: tuple, bryson: tuple, actuator, order: int,
                         integral: bool = False) -> LQRDesign:
    # Vehicle and Actuator are frozen dataclasses (hashable); the schedule depends on these
    # inputs only
    bounds = dict(bryson) or None
    pts = np.array(v_x)
    gains = np.array([lqr_gain(vehicle, v, bryson=bounds, actuator=actuator,
                               pade_order=order, integral=integral)[0] for v in pts])
    return LQRDesign(gains, pts, dict(BRYSON, **(bounds or {})), actuator, order, integral)


def state_feedback(vehicle: Vehicle, design: LQRDesign | None = None, *,
                   name: str = "controller") -> ct.NonlinearIOSystem:
    r"""The gain-scheduled path-error controller as a python-control system.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model.
    design : LQRDesign, optional
        Default :func:`lqr_schedule` of ``vehicle``.
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        From :func:`control.create_statefbk_iosystem` with ``(gains,
        points)`` scheduled on the input ``v_x``. Inputs
        ``e_y_ref, e_y_dot_ref, e_psi_ref, e_psi_dot_ref, v_x_ref`` (wanted
        errors), ``delta_ff`` [rad], then the measured
        ``e_y, e_y_dot, e_psi, e_psi_dot, v_x``; output ``delta`` [rad]:

        .. math:: \delta = \delta_{ff} - K(v_x)(e - e_{ref})
    """
    design = design or lqr_schedule(vehicle)
    design._path_errors_only("state_feedback")
    # only the sizes and names of this model are used: the gains carry the speed
    full = path_error_model(vehicle, float(design.points[0]), v_x_state=True)
    ctrl, _ = ct.create_statefbk_iosystem(
        full, design.schedule, gainsched_indices=["v_x"],
        xd_labels=[f"{s}_ref" for s in full.state_labels], ud_labels=["delta_ff"],
        name=name)
    return ctrl


def road_error_system(road: Road, *, name: str = "road_errors") -> ct.NonlinearIOSystem:
    r"""Static block: path errors of the car with respect to the reference point.

    Parameters
    ----------
    road : Road
        The road.
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_x, v_y, r, X, Y, psi`` (the speed first, as every system
        of the package); state ``s_ref`` [m], the reference
        point's arc length, :math:`\dot s_{ref} = v_x` (so :math:`s_{ref} =
        v_x t` at constant speed, and the profile's :math:`s(t)` when
        ``v_x`` follows a speed profile; start it at 0); outputs
        :data:`ERROR_STATES` and ``e_x`` (along-track) from
        :func:`lazyveh_ctrl.core.closedloop.path_errors`; on a banked road
        (:attr:`lazyveh_ctrl.roads.Road.banked`) also ``phi``, the road roll
        under the reference point [rad] (:meth:`lazyveh_ctrl.roads.Road.roll`
        at ``s_ref``), for the plant's road-roll input.
    """
    bank = road.bank if road.banked else None
    length = road.length

    def updfcn(t, x, u, params):
        return np.array([u[0]])

    def outfcn(t, x, u, params):
        v_x, v_y, r, big_x, big_y, psi = u
        # the core's evaluation, per call of the integrator (Road.evaluate checks its input)
        errs = path_errors(np.array([v_y, r, big_x, big_y, psi]), v_x,
                           geometry.evaluate(road.pieces, x[0]))
        if bank is None:
            return errs
        return np.append(errs, bank.at(float(x[0]), length))

    outputs = list(ERROR_STATES) + ["e_x"] + ([ROLL_INPUT] if bank is not None else [])
    return ct.nlsys(updfcn, outfcn, inputs=["v_x", "v_y", "r", "X", "Y", "psi"],
                    states=["s_ref"], outputs=outputs, name=name)


def closed_loop_system(vehicle: Vehicle, road: Road, *, plant: Vehicle | None = None,
                       design: LQRDesign | None = None, actuator: Actuator | None = None,
                       pade_order: int = PADE_ORDER) -> ct.InterconnectedSystem:
    r"""Path model (1.55) of the plant with the path-error controller, interconnected.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model (the gains).
    road : Road
        The road. On a banked road (:attr:`lazyveh_ctrl.roads.Road.banked`)
        the plant is ``path_model(plant, road_roll=True)`` and takes the road
        roll under the reference point from ``road_errors.phi``.
    plant : Vehicle, optional
        The simulated car (default ``vehicle``): the default ``params``.
    design : LQRDesign, optional
        Gain schedule (default :func:`lqr_schedule` of ``vehicle``), on the
        path errors alone.
    actuator : Actuator, optional
        The steering actuator between the controller and the plant,
        :func:`lazyveh_ctrl.actuator.actuator_system` (its delay as
        :func:`control.pade` of ``pade_order``); default none.
    pade_order : int
        1 to 10.

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``v_x`` [m/s], ``delta_ff`` [rad] and the wanted errors
        ``e_y_ref, e_y_dot_ref, e_psi_ref, e_psi_dot_ref``; states those of
        the plant (``plant.v_y`` ...), the reference point's arc length
        ``road_errors.s_ref`` [m] (:func:`road_error_system`, start it at 0)
        and the actuator's (``actuator.pade[i]``, ``actuator.delta``);
        outputs ``v_y, r, X, Y, psi, a_y,
        delta`` (the wheel's), :data:`ERROR_STATES`, ``e_x`` and
        ``delta_cmd`` (the controller's). Drive it with
        :func:`control.input_output_response`.

    Notes
    -----
    The plant travels as python-control's ``params``, as in python-control's
    ``steering-gainsched.py``: the keys are the physical fields of
    :meth:`Vehicle.to_dict` (:func:`lazyveh_ctrl.plant.vehicle_params`), the
    system's defaults are those of ``plant``, and
    ``ct.input_output_response(sys, T, U, X0, params=vehicle_params(other))``
    simulates another plant under the same controller without a new system.
    The plant's update and output functions read every key from ``params``
    (:func:`lazyveh_ctrl.plant.params_array`); none has a default of its own.
    The controller's gains do not depend on ``params``.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle, roads
    >>> car = Vehicle.from_preset("chapter")
    >>> sys = closed_loop_system(car, roads.chapter_road_2())
    >>> sys.params["mass"] == car.mass
    True
    """
    plant = plant or vehicle
    ctrl = state_feedback(vehicle, design)
    banked = road.banked
    full = path_model(plant, road_roll=banked)
    defaults = vehicle_params(plant)

    def outfcn(t, x, u, params):
        # the ICR outputs of the full model are infinite on straights, which the
        # interconnection's algebraic solver cannot carry: keep states and a_y
        return np.append(x, lateral_acceleration(params_array(params), u[0], x[0], x[1], u[1]))

    car = ct.nlsys(full.updfcn, outfcn, inputs=list(full.input_labels),
                   states=list(full.state_labels),
                   outputs=list(full.state_labels) + ["a_y"], params=defaults, name="plant")
    errs = road_error_system(road)
    # on a banked road the plant's roll is the road's under the reference point
    roll = [[f"plant.{ROLL_INPUT}", f"road_errors.{ROLL_INPUT}"]] if banked else []
    refs = [f"{s}_ref" for s in ERROR_STATES]
    systems, steer = [car, errs, ctrl], [["plant.delta", "controller.delta"]]
    if actuator is not None and not actuator.ideal:
        systems.append(actuator_system(actuator, pade_order, name="actuator"))
        steer = [["actuator.delta_cmd", "controller.delta"], ["plant.delta", "actuator.delta"]]
    return ct.interconnect(
        systems,
        connections=[["road_errors.v_y", "plant.v_y"], ["road_errors.r", "plant.r"],
                     ["road_errors.X", "plant.X"], ["road_errors.Y", "plant.Y"],
                     ["road_errors.psi", "plant.psi"]]
                    + [[f"controller.{s}", f"road_errors.{s}"] for s in ERROR_STATES]
                    + steer + roll,
        inplist=[["plant.v_x", "road_errors.v_x", "controller.v_x", "controller.v_x_ref"],
                 "controller.delta_ff"] + [f"controller.{s}" for s in refs],
        inputs=["v_x", "delta_ff"] + refs,
        outlist=["plant.v_y", "plant.r", "plant.X", "plant.Y", "plant.psi", "plant.a_y",
                 "actuator.delta" if len(systems) > 3 else "controller.delta"]
                + [f"road_errors.{s}" for s in ERROR_STATES + ("e_x",)] + ["controller.delta"],
        outputs=["v_y", "r", "X", "Y", "psi", "a_y", "delta"] + list(ERROR_STATES)
                + ["e_x", "delta_cmd"],
        params=defaults, name="closed_loop")


def loop_transfer(vehicle: Vehicle, v_x, *, plant: Vehicle | None = None,
                  design: LQRDesign | None = None) -> ct.StateSpace:
    r"""Loop transfer function at ``delta`` of the linearised closed loop at a speed.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model (gains).
    v_x : float
        Speed [m/s].
    plant : Vehicle, optional
        The car in the loop (default ``vehicle``).
    design : LQRDesign, optional
        Gain schedule (default :func:`lqr_schedule` of ``vehicle``).

    Returns
    -------
    control.StateSpace
        :math:`L(s) = K(v_x)\,(sI - A_e)^{-1} B_e` from ``delta`` to the
        feedback steer, built with :func:`control.interconnect` on named
        signals; the loop is :math:`u = -L u`, so
        ``ct.stability_margins(L)`` gives the margins at the steer input.

    Examples
    --------
    >>> import control as ct
    >>> from lazyveh_ctrl import Vehicle
    >>> L = loop_transfer(Vehicle.from_preset("chapter"), 22.0)
    >>> gm, pm, *_ = ct.stability_margins(L)
    >>> bool(pm > 45.0)
    True
    """
    v = check_speed(v_x, single=True)
    design = design or lqr_schedule(vehicle)
    design._path_errors_only("loop_transfer (lazyveh_ctrl.margins.loop_gain has the actuator)")
    err = path_error_model(plant or vehicle, v)
    k = design.gain(v)
    gain = ct.ss(np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((1, 0)), k[None, :],
                 inputs=list(ERROR_STATES), outputs=["delta_fb"], name="lqr")
    loop = ct.interconnect([err, gain], inputs=["delta"], outputs=["delta_fb"],
                           name=f"loop_vx_{v:g}".replace(".", "p"))
    return ct.ss(loop.A, loop.B, loop.C, loop.D, inputs=["delta"], outputs=["delta_fb"],
                 name=loop.name)
