r"""The steering actuator: pure delay, first-order lag and limits between command and wheel.

Every steering law of the package computes a *commanded* steer
:math:`\delta_{cmd}`; the tires see the road-wheel steer :math:`\delta` that
the steering system delivers. An :class:`Actuator` describes that system by
four optional parts, applied in this order:

1. a pure delay :math:`T_d` [s]: :math:`u(t) = \delta_{cmd}(t - T_d)` (the
   command before the run is the first one);
2. the angle limit :math:`\delta_{max}` [rad], a saturation of the delayed
   command, :math:`u_s = \mathrm{sat}_{\delta_{max}}(u)` (the steering lock:
   the wheel never turns past it);
3. a first-order lag :math:`\tau_s` [s], :math:`\dot\delta = (u_s -
   \delta)/\tau_s` (:math:`\delta = u_s` without a lag);
4. the rate limit :math:`\dot\delta_{max}` [rad/s] on the lag:
   :math:`\dot\delta = \mathrm{sat}_{\dot\delta_{max}}((u_s - \delta)/\tau_s)`;
   without a lag the wheel follows :math:`u_s` as fast as the limit allows (in
   the fast kernel, over each RK4 step: :math:`\delta = \delta_i +
   \mathrm{sat}_{\dot\delta_{max}(t - t_i)}(u_s - \delta_i)`, the command itself
   where the limit does not bind); the python-control system and
   :func:`command_response` need a lag for it.

Without limits the actuator is linear, :math:`\delta(s) = e^{-sT_d}/(\tau_s s
+ 1)\,\delta_{cmd}(s)`. python-control has no delays: :func:`actuator_system`
is the actuator as a :class:`control.NonlinearIOSystem` with the delay as the
Pade approximant :func:`control.pade` of a stated order (1 to 10), for
:func:`control.interconnect`; :func:`linear_system` its linear part, a
:class:`control.StateSpace`. :func:`command_response` is the actuator driven
by a known command (linear between samples), the delay exact.

A :class:`~lazyveh_ctrl.Vehicle` carries one (its ``actuator``, the
``[actuator]`` table of a vehicle file, :doc:`/file_formats`); the default
``Actuator()`` is the ideal actuator of the chapter, :math:`\delta =
\delta_{cmd}`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from .errors import LazyVehError, check_numbers, plain

if TYPE_CHECKING:  # pragma: no cover
    import control as ct

__all__ = [
    "ACTUATOR_KEYS",
    "ACTUATOR_UNITS",
    "PADE_ORDER",
    "PADE_ORDERS",
    "Actuator",
    "ActuatorError",
    "actuator_system",
    "check_delay_within",
    "check_pade_order",
    "command_response",
    "linear_system",
]

#: Default order of the Pade approximant of the delay (:func:`control.pade`).
PADE_ORDER = 6
#: The Pade orders allowed [-]: 1 to 10 (python-control's ``pade`` loses accuracy beyond).
PADE_ORDERS = (1, 10)
#: The fields of :class:`Actuator` (the keys of an ``[actuator]`` table) and their units.
ACTUATOR_UNITS = {"T_d": "s", "tau_s": "s", "delta_max": "rad", "delta_rate_max": "rad/s"}
ACTUATOR_KEYS = tuple(ACTUATOR_UNITS)


class ActuatorError(LazyVehError):
    """A bad actuator parameter, Pade order or a delay the run cannot hold."""


def _number(name: str, value) -> float:
    unit = ACTUATOR_UNITS[name]
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ActuatorError(f"{name} must be a number in {unit}, got {plain(value)}",
                            argument=name)
    try:
        return float(value)
    except OverflowError:
        raise ActuatorError(f"{name} must be a finite number in {unit}, got an integer of "
                            f"{len(str(abs(value)))} digits", argument=name) from None


@dataclasses.dataclass(frozen=True)
class Actuator:
    r"""The steering system between the commanded and the road-wheel steer.

    Parameters
    ----------
    T_d : float
        Pure delay :math:`T_d` [s], finite and >= 0 (default 0: none).
    tau_s : float
        Time constant :math:`\tau_s` of the first-order lag [s], finite and
        >= 0 (default 0: none).
    delta_max : float or None
        Angle limit [rad], finite and > 0; None: none.
    delta_rate_max : float or None
        Rate limit [rad/s], finite and > 0, on the lag (or, without one, on
        the wheel's follower of the command); None: none.

    Raises
    ------
    ActuatorError
        A value that is not a number, a negative or non-finite delay or time
        constant, or a limit <= 0 or not finite; the message names the
        field, its unit, the value and what is allowed.

    Examples
    --------
    >>> act = Actuator(T_d=0.2, tau_s=0.1)
    >>> act.total_lag, act.ideal, act.linear
    (0.30000000000000004, False, True)
    >>> Actuator(T_d=-0.1)
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.actuator.ActuatorError: T_d must be finite and >= 0 s, got -0.1
    """

    T_d: float = 0.0
    tau_s: float = 0.0
    delta_max: float | None = None
    delta_rate_max: float | None = None

    def __post_init__(self):
        for name in ("T_d", "tau_s"):
            v = _number(name, getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise ActuatorError(f"{name} must be finite and >= 0 {ACTUATOR_UNITS[name]}, "
                                    f"got {plain(v)}", argument=name)
            object.__setattr__(self, name, v)
        for name in ("delta_max", "delta_rate_max"):
            if getattr(self, name) is None:
                continue
            v = _number(name, getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise ActuatorError(f"{name} must be finite and > 0 {ACTUATOR_UNITS[name]} "
                                    f"(or None: no limit), got {plain(v)}", argument=name)
            object.__setattr__(self, name, v)

    @classmethod
    def from_dict(cls, table, where: str = "actuator") -> Actuator:
        """An actuator from a mapping of its fields (an ``[actuator]`` table).

        Raises
        ------
        ActuatorError
            Not a mapping, an unknown key, or a bad value (``where`` names the table).
        """
        if isinstance(table, Actuator):
            return table
        if not isinstance(table, dict):
            raise ActuatorError(f"{where} must be an Actuator or a table of its fields "
                                f"({', '.join(ACTUATOR_KEYS)}), got {plain(table)}")
        unknown = sorted(set(table) - set(ACTUATOR_KEYS))
        if unknown:
            raise ActuatorError(f"unknown {where} key(s) {unknown}; allowed: "
                                f"{', '.join(ACTUATOR_KEYS)}")
        return cls(**table)

    @property
    def ideal(self) -> bool:
        """Whether the wheel gets the command at once and without limit (the chapter's)."""
        return self == Actuator()

    @property
    def linear(self) -> bool:
        """Whether the actuator has no limits (delay and lag only)."""
        return self.delta_max is None and self.delta_rate_max is None

    @property
    def total_lag(self) -> float:
        r""":math:`T_d + \tau_s` [s]: the actuator's lag at low frequency (group delay at 0)."""
        return self.T_d + self.tau_s

    def without_limits(self) -> Actuator:
        """The same delay and lag, no limits."""
        return Actuator(self.T_d, self.tau_s)

    def with_limits(self, delta_max=None, delta_rate_max=None) -> Actuator:
        """The same delay and lag, the tighter of its own limits and these [rad], [rad/s].

        None: that limit of its own (none if it has none).
        """
        def tighter(own, new):
            return own if new is None else new if own is None else min(own, new)

        return Actuator(self.T_d, self.tau_s, tighter(self.delta_max, delta_max),
                        tighter(self.delta_rate_max, delta_rate_max))

    def check_rate_limit_has_lag(self, what: str) -> None:
        """Refuse a rate limit without a lag where ``what`` models the rate on the lag.

        Raises
        ------
        ActuatorError
            ``delta_rate_max`` given with ``tau_s = 0``.
        """
        if self.delta_rate_max is not None and self.tau_s == 0.0:
            raise ActuatorError(
                f"delta_rate_max = {plain(self.delta_rate_max)} rad/s: {what} limits the "
                "rate of the lag's state and needs a lag tau_s > 0 s, got tau_s = 0 (the "
                "fast kernel of follow_road runs it without)", argument="delta_rate_max",
                mentions=("tau_s",))

    def to_dict(self) -> dict:
        """The fields as a plain dict [s, s, rad, rad/s]; ``Actuator(**a.to_dict()) == a``."""
        return dataclasses.asdict(self)


def check_pade_order(order) -> int:
    """The Pade order as an int in :data:`PADE_ORDERS`, or :class:`ActuatorError`.

    Examples
    --------
    >>> check_pade_order(11)
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.actuator.ActuatorError: pade_order must be an integer from 1 to 10 [-], got 11
    """
    low, high = PADE_ORDERS
    ok = not isinstance(order, bool) and isinstance(order, int | np.integer)
    if not (ok and low <= order <= high):
        raise ActuatorError(f"pade_order must be an integer from {low} to {high} [-], got "
                            f"{plain(order)}", argument="pade_order")
    return int(order)


def check_delay_within(actuator: Actuator, duration: float) -> None:
    """Refuse a delay longer than the run: nothing commanded would reach the wheel.

    Parameters
    ----------
    actuator : Actuator
        The run's actuator.
    duration : float
        The run's length [s].

    Raises
    ------
    ActuatorError
        ``T_d >= duration``, naming both.
    """
    if actuator.T_d >= duration:
        raise ActuatorError(f"T_d must be shorter than the run, {duration:.6g} s, got "
                            f"{plain(actuator.T_d)} s", argument="T_d")


def _pade_matrices(T_d: float, order: int):
    """State-space matrices of ``ct.pade(T_d, order)`` (empty for no delay)."""
    import control as ct

    if T_d == 0.0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
    num, den = ct.pade(T_d, order)
    p = ct.ss(ct.tf(num, den))
    return p.A, p.B, p.C, p.D


def linear_system(actuator: Actuator, pade_order: int = PADE_ORDER, *,
                  name: str = "actuator") -> ct.StateSpace:
    r"""The linear part of the actuator (no limits): Pade delay then lag.

    Parameters
    ----------
    actuator : Actuator
        The actuator (its limits are ignored).
    pade_order : int
        Order of :func:`control.pade` for the delay, 1 to 10.
    name : str
        System name.

    Returns
    -------
    control.StateSpace
        Input ``delta_cmd`` [rad], output ``delta`` [rad]; states
        ``pade[0]..`` (with a delay) and ``delta`` (with a lag):
        :math:`\mathrm{pade}(T_d)(s)/(\tau_s s + 1)`, DC gain 1.

    Raises
    ------
    ActuatorError
        ``pade_order`` outside 1..10.

    Examples
    --------
    >>> import control as ct
    >>> sys = linear_system(Actuator(T_d=0.2, tau_s=0.1), 4)
    >>> sys.nstates, round(float(ct.dcgain(sys)), 12)
    (5, 1.0)
    """
    import control as ct

    order = check_pade_order(pade_order)
    a, b, c, d = _pade_matrices(actuator.T_d, order)
    n = a.shape[0]
    states = [f"pade[{i}]" for i in range(n)]
    if actuator.tau_s > 0:
        tau = actuator.tau_s
        a = np.block([[a, np.zeros((n, 1))], [c / tau, -np.ones((1, 1)) / tau]])
        b = np.vstack([b, d / tau])
        c = np.append(np.zeros(n), 1.0)[None, :]
        d = np.zeros((1, 1))
        states.append("delta")
    return ct.ss(a, b, c, d, inputs=["delta_cmd"], outputs=["delta"], states=states, name=name)


def actuator_system(actuator: Actuator, pade_order: int = PADE_ORDER, *,
                    name: str = "actuator") -> ct.NonlinearIOSystem:
    r"""The actuator as a python-control system, limits included.

    Parameters
    ----------
    actuator : Actuator
        The actuator.
    pade_order : int
        Order of :func:`control.pade` for the delay, 1 to 10.
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``delta_cmd`` [rad], output ``delta`` [rad], the states of
        :func:`linear_system`: the module's four parts in order, the delay
        by its Pade approximant. Join it to a plant with
        :func:`control.interconnect` (``plant.delta`` from ``actuator.delta``).

    Raises
    ------
    ActuatorError
        ``pade_order`` outside 1..10; a rate limit without a lag.

    Examples
    --------
    >>> act = actuator_system(Actuator(tau_s=0.1, delta_max=0.05))
    >>> act.state_labels, float(act.dynamics(0.0, [0.0], [0.1])[0])  # (lock - 0)/tau_s
    (['delta'], 0.5)
    """
    import control as ct

    order = check_pade_order(pade_order)
    actuator.check_rate_limit_has_lag("the python-control actuator")
    a, b, c, d = _pade_matrices(actuator.T_d, order)
    n = a.shape[0]
    dmax, rmax, tau = actuator.delta_max, actuator.delta_rate_max, actuator.tau_s
    states = [f"pade[{i}]" for i in range(n)] + (["delta"] if tau > 0 else [])
    bv, cv, dv = b[:, 0], c[0], float(d[0, 0])

    def wheel_input(x, u):
        # the delayed command, then the lock
        ud = float(cv @ x[:n]) + dv * float(u[0]) if n else float(u[0])
        return ud if dmax is None else min(max(ud, -dmax), dmax)

    def updfcn(t, x, u, params):
        dx = np.empty(len(states))
        if n:
            dx[:n] = a @ x[:n] + bv * float(u[0])
        if tau > 0:
            rate = (wheel_input(x, u) - x[n]) / tau
            dx[n] = rate if rmax is None else min(max(rate, -rmax), rmax)
        return dx

    def outfcn(t, x, u, params):
        return np.array([x[n] if tau > 0 else wheel_input(x, u)])

    return ct.nlsys(updfcn, outfcn, inputs=["delta_cmd"], outputs=["delta"], states=states,
                    name=name)


def command_response(actuator: Actuator, timepts, delta_cmd, *, delta0=None,
                     rtol: float = 1e-10, atol: float = 1e-12) -> np.ndarray:
    r"""The road-wheel steer of the actuator under a known command, the delay exact.

    Parameters
    ----------
    actuator : Actuator
        The actuator.
    timepts : array_like, shape (n_t,)
        Increasing times [s].
    delta_cmd : array_like, shape (n_t,)
        The command [rad], linear between samples; before ``timepts[0]`` it
        is ``delta_cmd[0]``.
    delta0 : float, optional
        The lag's initial state [rad]; default the delayed, limited command
        at the start (the actuator at rest).
    rtol, atol : float
        Tolerances of :func:`scipy.integrate.solve_ivp` (DOP853) for the lag.

    Returns
    -------
    ndarray, shape (n_t,)
        :math:`\delta` at ``timepts`` [rad].

    Notes
    -----
    The delayed command :math:`\delta_{cmd}(t - T_d)` is a known function
    of time (linear interpolation), so the lag and its limits are an
    ordinary differential equation, integrated piecewise between the
    kinks of the delayed command (:func:`scipy.integrate.solve_ivp`).
    """
    from scipy.integrate import solve_ivp

    actuator.check_rate_limit_has_lag("command_response")
    t = check_numbers("timepts", timepts, "s", ActuatorError)
    u = check_numbers("delta_cmd", delta_cmd, "rad", ActuatorError)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0) or u.shape != t.shape:
        raise ActuatorError(f"timepts must be increasing and delta_cmd of its shape {t.shape}, "
                            f"got {u.shape}")
    dmax, rmax, tau = actuator.delta_max, actuator.delta_rate_max, actuator.tau_s

    def wheel_input(s):
        ud = np.interp(s - actuator.T_d, t, u)
        return ud if dmax is None else np.clip(ud, -dmax, dmax)

    if tau == 0.0:
        return np.asarray(wheel_input(t), dtype=float)

    def rhs(s, x):
        rate = (wheel_input(s) - x[0]) / tau
        return [rate if rmax is None else min(max(rate, -rmax), rmax)]

    x = float(wheel_input(t[0])) if delta0 is None else float(delta0)
    kinks = np.union1d(t[[0, -1]], np.clip(t + actuator.T_d, t[0], t[-1]))
    out = np.empty(t.size)
    out[0] = x
    for lo, hi in zip(kinks[:-1], kinks[1:], strict=True):
        sel = (t > lo) & (t <= hi)
        t_eval = np.union1d(t[sel], [hi])
        sol = solve_ivp(rhs, (lo, hi), [x], method="DOP853", rtol=rtol, atol=atol,
                        t_eval=t_eval)
        out[sel] = sol.y[0, :np.count_nonzero(sel)]
        x = float(sol.y[0, -1])
    return out
