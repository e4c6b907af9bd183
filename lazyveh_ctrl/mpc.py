r"""Constrained model-predictive steering on the path-error model, solved by OSQP.

:func:`follow_mpc` (``follow_road(..., feedback="mpc", mpc=MPCOptions(...))``)
drives one linear plant along a road, at a constant speed or along a
:class:`~lazyveh_ctrl.speed_profile.SpeedProfile`, with a linear MPC
around the chosen feed-forward (static, preview or inverse, Sect. 1.3.4):
the MPC only corrects the small error the lazy feed-forward leaves.

The prediction model, at the MPC step :math:`\Delta t`: the path-error model
of :func:`lazyveh_ctrl.steering.path_error_model` (Rajamani's eq. (2.45) from
eq. (1.14)), driven by the wheel steer; the wheel follows the command
through the actuator's first-order lag :math:`\tau_s` (a state) and its delay
:math:`T_d` (an integer number of steps: a shift register of past rates,
exact on the grid). The decision variable is the command's *rate*
:math:`w_k`, held over a step, so the command is piecewise linear: its
angle at the samples and its rate are hard bounds that hold at every
instant, and the model is the exact discretisation (matrix exponential) of
that hold. Every variable is the deviation from the feed-forward's nominal
response (:meth:`lazyveh_ctrl.steering.FeedForward.error_reference`), so at a
constant speed the model is time-invariant and only the bounds change from
step to step. Along a speed profile the prediction is time-varying: stage
:math:`k` of the horizon is the model at the profile's speed at
:math:`t + k\Delta t` (one stacked matrix exponential for the run), written
into the QP's sparsity pattern each step (:meth:`MPCController.schedule`,
OSQP's ``update(Ax=, Px=)``), with the terminal cost the DARE's at the
horizon's last speed (to :data:`TERMINAL_SPEED_STEP`).

The QP over :math:`z = (x_0..x_N, w_0..w_{N-1}, s^{lane}_1..s^{lane}_N,
s^{a_y}_1..s^{a_y}_N)`:

.. math::

    \min \tfrac12\sum_{k<N} (x_k^T Q x_k + r_w w_k^2) + \tfrac12 x_N^T P x_N
    + \sum_k (\tfrac12\rho_2 s_k^2 + \rho_1 s_k)

with :math:`P` the DARE solution of :math:`(A_d, B_d, Q, r_w)` (so without
active constraints the first move is the discrete LQR's), subject to the
dynamics, :math:`|\delta_{cmd}| \le \delta_{max}`, :math:`|\dot\delta_{cmd}|
\le \dot\delta_{max}` (hard), and :math:`|e_y| \le e_{max} + s^{lane}`,
:math:`|a_y| \le a_{y,max} + s^{a_y}` (soft; :math:`a_y = \dot v_y + v_x r`
of eq. (1.14), linear in the state). OSQP solves it; the problem is set up
once and each step only ``update(l=..., u=...)`` and a warm start from the
shifted previous solution (primal and dual). Where a bound is active nearly
all along the horizon (the rate-limited lane change) ADMM converges slowly:
OSQP's iterate at ``max_iter`` is then finished by an active-set step on the
KKT system (:meth:`MPCController.complete`), accepted only where the KKT
conditions certify it as the QP's optimum (before: 17 of 173 steps of that
lane change fell back). A step neither solves falls back to the shifted
previous plan, and the :class:`MPCReport` counts both.

Offset-free (:attr:`MPCOptions.disturbance_time`): a plant that is not the
model (a worn car, C1 x 1.2, C2 x 0.8) needs a steer the model does not
predict, and a proportional law (the LQR, or this MPC trusting its model)
answers with a standing error in the arcs. The MPC's own is about 3x the
LQR's: its discrete gain on :math:`e_y`, relative to its weight on the
command, is 0.31 against the LQR's 0.5 at 22 m/s (road 2, worn plant: 19.7
against 6.5 mm). So the MPC estimates the model's error as a constant
disturbance :math:`d` on the four path errors, the one-step prediction error
:math:`x_k - A x_{k-1} - B w_{k-1}` filtered at the time constant
:math:`\tau_d`, predicts with :math:`x_{k+1} = A x_k + B w_k + B_d d`, and
weights the distance to the model's equilibrium :math:`x_s` with that
disturbance at :math:`e_y = 0` (Pannocchia and Rawlings' offset-free MPC:
:math:`d` has as many components as the measured errors). A limit the MPC
knows (a saturated rate) is in its prediction, so the estimate does not wind
up on it.

The plant runs in a discrete-time loop at the MPC's step (the fast
closed-loop kernel of :mod:`lazyveh_ctrl.core.closedloop` cannot host an
optimiser): RK4 on eq. (1.14) and the pose kinematics of the reference
frame, with the actuator's lag and delay, between the MPC's samples.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from . import steering
from .actuator import Actuator
from .core import closedloop
from .core.model import state_matrices
from .errors import OptionError, check_positive
from .vehicle import Vehicle

__all__ = ["DISTURBANCE_TIME", "MAX_HORIZON", "MPCController", "MPCOptions", "MPCReport",
           "MPCRun", "PredictionModel", "StepInfo", "WEIGHT_KEYS", "follow_mpc",
           "prediction_model"]

#: Largest horizon [steps] :class:`MPCOptions` accepts (the QP grows linearly in it).
MAX_HORIZON = 500
#: Keys of ``MPCOptions.weights``: Bryson's-rule bounds, :data:`lazyveh_ctrl.steering.BRYSON`
#: and ``delta_rate`` [rad/s] for the command's rate.
WEIGHT_KEYS = tuple(steering.BRYSON) + ("delta_rate",)
_WEIGHT_UNITS = {"e_y": "m", "e_y_dot": "m/s", "e_psi": "rad", "e_psi_dot": "rad/s",
                 "delta": "rad", "delta_rate": "rad/s"}
#: Default Bryson bound on the command's rate [rad/s]: large, so the rate is nearly free
#: in the cost and the LQR's weights dominate.
DELTA_RATE_BOUND = 1.0
#: Default time constant of the offset-free disturbance estimate [s]
#: (:attr:`MPCOptions.disturbance_time`).
DISTURBANCE_TIME = 0.2
#: Tolerance of the KKT conditions that certify :meth:`MPCController.complete`'s solution
#: (primal feasibility relative to the bound's size, multiplier signs, stationarity).
KKT_TOL = 1e-7
#: OSQP runs of ``max_iter`` iterations a step may take, each going on from the last
#: iterate, while :meth:`MPCController.complete` cannot certify one (a cold start with a
#: bound active nearly all along the horizon takes about 550 iterations).
SOLVE_ATTEMPTS = 3
#: Active-set rounds of :meth:`MPCController.complete`.
COMPLETION_ROUNDS = 10
#: Speed step [m/s] of the terminal costs along a speed profile (a DARE per step).
TERMINAL_SPEED_STEP = 0.5
#: Slack below which a soft constraint counts as held [m or m/s^2].
SLACK_TOL = 1e-6


@dataclasses.dataclass(frozen=True)
class MPCOptions:
    r"""Settings of the constrained MPC (:func:`follow_mpc`).

    Attributes
    ----------
    horizon : int
        Prediction horizon :math:`N` [steps], 1 to :data:`MAX_HORIZON`.
    dt : float
        MPC step :math:`\Delta t` [s], finite and > 0, a whole number of the
        run's steps (``FollowOptions.dt``, the plant's samples).
        An actuator delay must be a whole number of steps.
    weights : dict or None
        Bryson's-rule bounds overriding :data:`lazyveh_ctrl.steering.BRYSON`
        (``e_y`` [m], ``e_y_dot`` [m/s], ``e_psi`` [rad], ``e_psi_dot``
        [rad/s], ``delta`` [rad], on the command) and ``delta_rate`` [rad/s]
        (default :data:`DELTA_RATE_BOUND`): :math:`Q = \mathrm{diag}(1/b^2)`,
        :math:`r_w = 1/b_{rate}^2`.
    lane_half_width : float
        Soft bound on :math:`|e_y|` [m].
    a_y_max : float or None
        Soft bound on the model's :math:`|a_y|` [m/s^2]; None: the run's
        ``limits.a_y_max`` or the plant tire's (:func:`lazyveh_ctrl.feasibility.a_y_limit`).
    slack_weight : float
        :math:`\rho_2` (quadratic) and :math:`\rho_1 = \rho_2/10` (linear)
        penalty on the slacks, > 0.
    eps : float
        OSQP's ``eps_abs`` and ``eps_rel``, > 0.
    max_iter : int
        OSQP's iteration limit per step, >= 1.
    polish : bool
        OSQP's solution polishing: an extra KKT solve each step, about half of
        a step's time at N = 50 (road 2, 22 m/s: median 1.1 -> 0.5 ms), for
        moves that differ by 1e-7 rad/s; off by default (the loop clips the
        rate to its hard bound exactly, and :meth:`MPCController.complete`
        finishes what OSQP leaves unconverged).
    disturbance_time : float or None
        Time constant [s] of the offset-free estimate of the model's error
        (:class:`MPCController`'s ``d``: the one-step prediction error of the
        four path errors, filtered with :math:`\lambda = 1 - e^{-\Delta t/\tau}`),
        finite and > 0; None: no estimate (the MPC trusts its model, and a
        worn plant keeps a standing cross-track error in the arcs).

    Raises
    ------
    OptionError
        A horizon out of range, a dt, bound or weight that is not finite
        and > 0, an unknown weight key.

    Examples
    --------
    >>> MPCOptions(horizon=20, dt=0.05).horizon
    20
    >>> MPCOptions(horizon=0)
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.errors.OptionError: horizon must be an integer 1 to 500 MPC steps, got 0
    """

    horizon: int = 50
    dt: float = 0.05
    weights: Mapping | None = None
    lane_half_width: float = 2.0
    a_y_max: float | None = None
    slack_weight: float = 1e4
    eps: float = 1e-5
    max_iter: int = 300
    polish: bool = False
    disturbance_time: float | None = DISTURBANCE_TIME

    def __post_init__(self):
        n = self.horizon
        if (isinstance(n, bool) or not isinstance(n, int | np.integer)
                or not 1 <= n <= MAX_HORIZON):
            raise OptionError(f"horizon must be an integer 1 to {MAX_HORIZON} MPC steps, "
                              f"got {n!r}", argument="horizon")
        object.__setattr__(self, "dt", check_positive("mpc dt", self.dt, "s", OptionError))
        for name in ("lane_half_width", "slack_weight", "eps"):
            object.__setattr__(self, name, check_positive(
                f"mpc {name}", getattr(self, name), "m" if name == "lane_half_width" else "",
                OptionError))
        if self.a_y_max is not None:
            object.__setattr__(self, "a_y_max", check_positive(
                "mpc a_y_max", self.a_y_max, "m/s^2", OptionError))
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, int) \
                or self.max_iter < 1:
            raise OptionError(f"max_iter must be an integer >= 1 (OSQP), got {self.max_iter!r}",
                              argument="max_iter")
        if self.disturbance_time is not None:
            object.__setattr__(self, "disturbance_time", check_positive(
                "mpc disturbance_time", self.disturbance_time, "s", OptionError))
        if not isinstance(self.polish, bool):
            raise TypeError(f"mpc polish must be a bool, got {self.polish!r}")
        object.__setattr__(self, "weights", self.bounds())

    def bounds(self) -> dict:
        """The six Bryson bounds: ``steering.BRYSON``, ``delta_rate``, ``weights``."""
        out = dict(steering.BRYSON, delta_rate=DELTA_RATE_BOUND)
        if self.weights is None:
            return out
        if not isinstance(self.weights, Mapping):
            raise TypeError(f"mpc weights must be a dict, got {type(self.weights).__name__}")
        for key, val in self.weights.items():
            if key not in WEIGHT_KEYS:
                raise OptionError(f"weights key must be one of {', '.join(WEIGHT_KEYS)}; "
                                  f"got {key!r}", argument="weights")
            ok = not isinstance(val, bool) and isinstance(val, int | float | np.number)
            if not (ok and math.isfinite(val) and val > 0):
                raise OptionError(f"weights[{key!r}] (a Bryson bound) must be finite and "
                                  f"> 0 {_WEIGHT_UNITS[key]}, got {val!r}", argument="weights")
            out[key] = float(val)
        return out


@dataclasses.dataclass(frozen=True)
class PredictionModel:
    r"""The MPC's discrete model (deviations from the feed-forward): see :func:`prediction_model`.

    Attributes
    ----------
    A, B : ndarray
        :math:`x_{k+1} = A x_k + B w_k`.
    Q : ndarray
        State weight.
    r_w : float
        Rate weight.
    states : list of str
        ``e_y, e_y_dot, e_psi, e_psi_dot`` then ``wheel`` (a lag), ``cmd_delayed``, and
        with a delay ``rate[1]..rate[d]`` (the past rates, last first).
    cmd_row : ndarray
        The command as a function of the state: the delayed command plus
        :math:`\Delta t` times the rates since.
    i_wheel, i_delayed : int
        Indices of the wheel steer and the delayed command.
    delay_steps : int
        :math:`T_d/\Delta t`.
    a_y_row : ndarray
        :math:`a_y` deviation per state [m/s^2 per unit].
    """

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    r_w: float
    states: list
    cmd_row: np.ndarray
    i_wheel: int
    i_delayed: int
    delay_steps: int
    a_y_row: np.ndarray


def _delay_steps(actuator: Actuator | None, dt: float) -> int:
    t_d = 0.0 if actuator is None else actuator.T_d
    d = round(t_d / dt)
    if abs(d * dt - t_d) > 1e-9 * max(1.0, t_d):
        raise OptionError(f"mpc dt = {dt:g} s must divide the actuator's delay T_d = "
                          f"{t_d:g} s (the delay is a whole number of MPC steps)",
                          argument="mpc dt")
    return int(d)


def _continuous(vehicle: Vehicle, v_x: float, tau: float) -> np.ndarray:
    """The continuous model's ``[[A, b], [0, 0]]`` (path errors, lag, delayed command)."""
    err = steering.path_error_model(vehicle, v_x)
    lag = tau > 0
    nc = 4 + lag + 1
    ac = np.zeros((nc, nc))
    ac[:4, :4] = err.A
    i_wheel, i_del = (4, 5) if lag else (4, 4)
    ac[:4, i_wheel] += err.B[:, 0]
    if lag:
        ac[4, 4], ac[4, 5] = -1.0 / tau, 1.0 / tau
    big = np.zeros((nc + 1, nc + 1))
    big[:nc, :nc] = ac
    big[i_del, nc] = 1.0
    return big


def prediction_model(vehicle: Vehicle, v_x: float, options: MPCOptions,
                     actuator: Actuator | None = None, *,
                     phi: np.ndarray | None = None) -> PredictionModel:
    r"""The MPC's discrete model at one speed: path errors, actuator, the command's rate.

    Continuous states :math:`(e, \delta_w, c_d)`: the path errors of
    :func:`lazyveh_ctrl.steering.path_error_model` driven by the wheel
    steer :math:`\delta_w`, the lag :math:`\dot\delta_w = (c_d -
    \delta_w)/\tau_s` (absent when :math:`\tau_s = 0`: then :math:`\delta_w =
    c_d`), the delayed command :math:`\dot c_d = w_{k-d}`, discretised exactly
    (matrix exponential) for a rate held over the step. With a delay of
    :math:`d` steps the command :math:`c` and the past rates follow as a shift
    register.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model.
    v_x : float
        Speed [m/s].
    options : MPCOptions
    actuator : Actuator, optional
        Its delay and lag (its limits are the run's bounds, not the model).
    phi : ndarray, optional
        The matrix exponential of the continuous model times the step, if
        computed already (a speed profile's models take one stacked ``expm``).

    Returns
    -------
    PredictionModel
    """
    dt = options.dt
    d = _delay_steps(actuator, dt)
    tau = 0.0 if actuator is None else actuator.tau_s
    lag = tau > 0
    nc = 4 + lag + 1
    i_wheel, i_del = (4, 5) if lag else (4, 4)
    if phi is None:
        phi = scipy.linalg.expm(_continuous(vehicle, v_x, tau) * dt)
    ad_c, bd_c = phi[:nc, :nc], phi[:nc, nc]
    states = list(steering.ERROR_STATES) + (["wheel"] if lag else []) + ["cmd_delayed"]
    a, b = np.zeros((nc + d, nc + d)), np.zeros(nc + d)
    a[:nc, :nc] = ad_c
    cmd_row = np.zeros(nc + d)
    cmd_row[i_del] = 1.0
    if d == 0:
        b[:nc] = bd_c
    else:  # the command is the delayed one plus the d rates since: no state of its own
        a[:nc, nc + d - 1] = bd_c  # the rate d steps ago drives the delayed command
        b[nc] = 1.0
        for j in range(1, d):
            a[nc + j, nc + j - 1] = 1.0
        cmd_row[nc:] = dt
        states += [f"rate[{j}]" for j in range(1, d + 1)]
    lim = options.weights
    q = np.zeros((a.shape[0],) * 2)
    q[:4, :4] = np.diag([1.0 / lim[k] ** 2 for k in steering.ERROR_STATES])
    q += np.outer(cmd_row, cmd_row) / lim["delta"] ** 2
    mat_a, mat_b = state_matrices(vehicle.params, v_x)
    row = np.zeros(a.shape[0])  # a_y = A00 v_y + (A01 + v_x) r + B0 delta_w, eq. (1.14)
    row[1], row[2], row[3] = mat_a[0, 0], -mat_a[0, 0] * v_x, mat_a[0, 1] + v_x
    row[i_wheel] += mat_b[0]
    return PredictionModel(A=a, B=b.reshape(-1, 1), Q=q, r_w=1.0 / lim["delta_rate"] ** 2,
                           states=states, cmd_row=cmd_row, i_wheel=i_wheel, i_delayed=i_del,
                           delay_steps=d, a_y_row=row)


@dataclasses.dataclass(frozen=True)
class MPCReport:
    """What the MPC did in a run: solve times, iterations, fallbacks, slack used.

    Attributes
    ----------
    solve_times : ndarray
        Wall time of each step's update, warm start and solve [s].
    iterations : ndarray
        OSQP's iterations per step.
    fallbacks : list of tuple
        ``(t [s], status)`` of each step OSQP did not solve: the shifted previous
        plan was applied.
    slack : list of tuple
        ``(t [s], constraint, largest slack)`` of each step whose plan
        slackened a soft bound (``'lane'`` [m], ``'a_y'`` [m/s^2]) by more than
        :data:`SLACK_TOL`.
    cpu_times : ndarray or None
        The process's CPU time of the same [s] (on a shared machine the wall
        time includes waiting for a core).
    completed : list of float
        Times [s] of the steps OSQP left unconverged at ``max_iter`` whose
        iterate :meth:`MPCController.complete` finished (the KKT conditions
        hold): solved, not fallbacks.
    """

    solve_times: np.ndarray
    iterations: np.ndarray
    fallbacks: list
    slack: list
    completed: list = dataclasses.field(default_factory=list)
    cpu_times: np.ndarray | None = None

    @property
    def median(self) -> float:
        """Median solve time [s]."""
        return float(np.median(self.solve_times))

    @property
    def p99(self) -> float:
        """99th percentile solve time [s]."""
        return float(np.percentile(self.solve_times, 99))

    @property
    def max(self) -> float:
        """Largest solve time [s]."""
        return float(np.max(self.solve_times))

    def cpu(self) -> dict:
        """Median, p99 and max of :attr:`cpu_times` [s] (empty without them)."""
        if self.cpu_times is None or not self.cpu_times.size:
            return {}
        c = self.cpu_times
        return {"median": float(np.median(c)), "p99": float(np.percentile(c, 99)),
                "max": float(c.max())}

    #: Units of :meth:`to_dict`.
    UNITS = {"steps": "MPC steps", "solve_time": "s (wall: update, warm start, solve)",
             "solve_cpu": "s (the process's CPU time of the same)",
             "iterations": "OSQP iterations", "fallbacks": "[t s, OSQP status]",
             "slack": "[t s, constraint, largest slack m or m/s^2]",
             "completed": "t s (OSQP's iterate finished by the KKT active set)"}

    def to_dict(self) -> dict:
        """Plain numbers: steps, solve-time median/p99/max, iterations, fallbacks, slack."""
        return {"steps": int(self.solve_times.size),
                "solve_time": {"median": self.median, "p99": self.p99, "max": self.max},
                "solve_cpu": self.cpu(),
                "iterations": {"median": float(np.median(self.iterations)),
                               "max": int(self.iterations.max())},
                "fallbacks": [list(f) for f in self.fallbacks],
                "slack": [list(x) for x in self.slack],
                "completed": list(self.completed)}

    def summary(self) -> str:
        """One line: solve times, iterations, fallbacks and slack."""
        return (f"{self.solve_times.size} MPC steps: solve median {self.median * 1e3:.3g} ms, "
                f"p99 {self.p99 * 1e3:.3g} ms, max {self.max * 1e3:.3g} ms{self._cpu_text()}; "
                "iterations "
                f"median {np.median(self.iterations):.0f}, max {int(self.iterations.max())}; "
                f"{len(self.completed)} finished by the KKT active set, "
                f"{len(self.fallbacks)} not converged (shifted previous plan applied); "
                f"{len(self.slack)} with slack")

    def _cpu_text(self) -> str:
        c = self.cpu()
        return (f" (CPU median {c['median'] * 1e3:.3g} ms, p99 {c['p99'] * 1e3:.3g} ms)"
                if c else "")

    def __repr__(self) -> str:
        return f"MPCReport({self.summary()})"


class StepInfo(NamedTuple):
    """What one :meth:`MPCController.step` did."""

    #: Wall time of the update, warm start, solve (and completion) [s].
    seconds: float
    #: The process's CPU time of the same [s].
    cpu_seconds: float
    #: OSQP's iterations.
    iterations: int
    #: None when solved; else OSQP's status (and why the completion failed).
    status: str | None
    #: Largest lane slack [m] and a_y slack [m/s^2] of the plan applied.
    lane_slack: float
    a_y_slack: float
    #: Whether :meth:`MPCController.complete` finished OSQP's iterate.
    completed: bool


class MPCController:
    """The QP of the MPC, set up once in OSQP and updated in place each step.

    Parameters
    ----------
    model : PredictionModel
    options : MPCOptions
    delta_max, delta_rate_max : float
        Hard bounds on the command [rad] and its rate [rad/s] (inf: none).
    a_y_max : float
        Soft bound on the model's :math:`|a_y|` [m/s^2] (inf: none).
    """

    def __init__(self, model: PredictionModel, options: MPCOptions, delta_max: float,
                 delta_rate_max: float, a_y_max: float):
        import osqp

        self.model, self.options = model, options
        self.bounds = (float(delta_max), float(delta_rate_max), float(a_y_max))
        n, nx = options.horizon, model.A.shape[0]
        self.n, self.nx = n, nx
        p_term = scipy.linalg.solve_discrete_are(model.A, model.B, model.Q,
                                                 np.array([[model.r_w]]))
        self.p_terminal = p_term
        rho = options.slack_weight
        self.i_w = (n + 1) * nx
        self.i_sl = self.i_w + n
        self.i_sa = self.i_sl + n
        nz = self.i_sa + n
        # the cost's upper triangle from index arrays; the terminal block's CSC slots kept
        # for schedule()'s update(Px=)
        iu, ju = np.triu_indices(nx)
        k = np.arange(n)[:, None]
        diag = self.i_w + np.arange(3 * n)
        rows = np.concatenate([(k * nx + iu).ravel(), n * nx + iu, diag])
        cols = np.concatenate([(k * nx + ju).ravel(), n * nx + ju, diag])
        vals = np.concatenate([np.tile(model.Q[iu, ju], n), p_term[iu, ju],
                               np.full(n, model.r_w), np.full(2 * n, rho)])
        p_upper = sp.csc_matrix((vals, (rows, cols)), shape=(nz, nz))
        ids = sp.csc_matrix((np.arange(1.0, rows.size + 1), (rows, cols)), shape=(nz, nz))
        at = np.empty(rows.size, dtype=np.intp)
        at[ids.data.astype(np.intp) - 1] = np.arange(rows.size)
        self.p_slot = at[n * iu.size:(n + 1) * iu.size]
        self._triu = (iu, ju)
        q = np.zeros(nz)
        q[self.i_sl:] = rho / 10.0
        self.A = self._constraints()
        self.l, self.u = self._bounds(np.zeros(nx), np.zeros(n + 1), np.zeros(n + 1),
                                      np.zeros(n + 1))
        self.solver_p, self.q = p_upper, q
        self.solver = osqp.OSQP()
        self.solver.setup(self.solver_p, q, self.A, self.l, self.u,
                          eps_abs=options.eps, eps_rel=options.eps, max_iter=options.max_iter,
                          polishing=options.polish, warm_starting=True, verbose=False)
        self.solved = osqp.SolverStatus.OSQP_SOLVED
        self.unfinished = (osqp.SolverStatus.OSQP_MAX_ITER_REACHED,
                           osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
        self.plan = self.duals = None  # the last solution z and its multipliers
        # the offset-free target: x_s = A x_s + B_d d (w_s = 0) with e_y(x_s) = 0, least
        # squares (exact at a steady state of the loop, where x itself solves it)
        n_err = len(steering.ERROR_STATES)
        self.b_d = np.eye(nx)[:, :n_err]
        self.target = self._target(model.A)

    def _target(self, a):
        """The map d -> x_s of the offset-free target at the model ``a``."""
        nx = self.nx
        sel = np.zeros((1, nx))
        sel[0, 0] = 1.0
        return np.linalg.pinv(np.vstack([np.eye(nx) - a, sel]))[:, :nx] @ self.b_d

    def schedule(self, models, p_terminal) -> None:
        r"""Set the horizon's stages to the models of a speed profile (an LTV prediction).

        Stage :math:`k` (0..N-1) predicts :math:`x_{k+1} = A_k x_k + B_k w_k` with
        ``models[k]``, the :math:`a_y` row of :math:`x_k` (1..N) is ``models[k]``'s,
        and the terminal cost is ``p_terminal``; the matrices are written into the
        QP's sparsity pattern (OSQP's ``update(Ax=, Px=)``), not rebuilt. The
        offset-free target follows ``models[0]``.

        Parameters
        ----------
        models : sequence of PredictionModel
            N + 1 models (the same states, delay and weights as the controller's).
        p_terminal : ndarray
            Terminal cost matrix.
        """
        n = self.n
        a = np.stack([m.A for m in models[:n]])
        b = np.stack([m.B[:, 0] for m in models[:n]])
        ay = np.stack([m.a_y_row for m in models[1:n + 1]])
        data = self.A.data
        for name, vals in (("A", a), ("B", b), ("a_y5", ay), ("a_y6", ay)):
            start, count = self.slots[name]
            data[self.csc_index[start:start + count]] = vals.ravel()
        self.solver_p.data[self.p_slot] = p_terminal[self._triu]
        self.p_terminal = p_terminal
        self.solver.update(Px=self.solver_p.data, Ax=data)
        self.model = models[0]
        self.target = self._target(models[0].A)
        self._kkt = None

    def _constraints(self) -> sp.csc_matrix:
        """Rows: x_0, dynamics, command, rate, lane (2), lane slack, a_y (2), a_y slack.

        Built from index arrays (sparse ``kron``/``hstack`` cost 10 ms at N = 20). The
        blocks that depend on the speed, :math:`A_k`, :math:`B_k` and the :math:`a_y`
        rows, are stored dense (zeros included), so :meth:`set_stages` can write them
        with OSQP's ``update(Ax=)`` into the same sparsity pattern; ``self.slots``
        maps each block to its places in the CSC data.
        """
        m, n, nx = self.model, self.n, self.nx
        parts, slots = [], {}

        def put(name, r, c, v):
            r, c = np.broadcast_arrays(np.asarray(r), np.asarray(c))
            start = sum(p[0].size for p in parts)
            parts.append((r.ravel(), c.ravel(), np.broadcast_to(v, r.shape).ravel()))
            slots[name] = (start, r.size)

        k = np.arange(1, n + 1)[:, None, None]  # stages 1..N
        i, j = np.arange(nx)[None, :, None], np.arange(nx)[None, None, :]
        diag = np.arange((n + 1) * nx)
        put("eye", diag, diag, -1.0)
        put("A", k * nx + i, (k - 1) * nx + j, np.broadcast_to(m.A, (n, nx, nx)))
        put("B", k[:, :, 0] * nx + i[:, :, 0], self.i_w + k[:, :, 0] - 1,
            np.broadcast_to(m.B[:, 0], (n, nx)))
        row0 = (n + 1) * nx
        kk = np.arange(n)
        cols_x = (kk[:, None] + 1) * nx + np.arange(nx)[None, :]  # x_{k+1}
        nzc = np.flatnonzero(m.cmd_row)
        put("cmd", row0 + kk[:, None], cols_x[:, nzc], m.cmd_row[nzc])
        put("rate", row0 + n + kk, self.i_w + kk, 1.0)
        for b, sign in ((2, -1.0), (3, 1.0)):
            put(f"lane{b}", row0 + b * n + kk, cols_x[:, 0], 1.0)
            put(f"lane_slack{b}", row0 + b * n + kk, self.i_sl + kk, sign)
        put("sl", row0 + 4 * n + kk, self.i_sl + kk, 1.0)
        for b, sign in ((5, -1.0), (6, 1.0)):
            put(f"a_y{b}", row0 + b * n + kk[:, None], cols_x, m.a_y_row[None, :])
            put(f"a_y_slack{b}", row0 + b * n + kk, self.i_sa + kk, sign)
        put("sa", row0 + 7 * n + kk, self.i_sa + kk, 1.0)
        r, c, v = (np.concatenate(x) for x in zip(*parts, strict=True))
        shape = (row0 + 8 * n, self.i_sa + n)
        mat = sp.csc_matrix((v.astype(float), (r, c)), shape=shape)
        # where each entry landed in the CSC data (no (row, col) pair repeats)
        ids = sp.csc_matrix((np.arange(1, r.size + 1, dtype=float), (r, c)), shape=shape)
        self.csc_index = np.empty(r.size, dtype=np.intp)
        self.csc_index[ids.data.astype(np.intp) - 1] = np.arange(r.size)
        self.slots = slots
        return mat

    def _bounds(self, x0, cmd_ref, rate_ref, a_y_ref, d=None):
        """l, u for the deviation state ``x0``, the references at steps 0..N, disturbance ``d``.

        The two arrays are the controller's own, rewritten in place each step where
        they change (the equalities, the command, rate and a_y rows).
        """
        n, nx = self.n, self.nx
        nd = (n + 1) * nx
        dmax, rmax, amax = self.bounds
        if getattr(self, "_lu", None) is None:
            lane = self.options.lane_half_width
            inf, zero = np.full(n, np.inf), np.zeros(n)
            self._lu = (np.concatenate([np.zeros(nd + 2 * n), -inf, np.full(n, -lane), zero,
                                        -inf, zero, zero]),
                        np.concatenate([np.zeros(nd + 2 * n), np.full(n, lane), inf, inf,
                                        zero, inf, inf]))
        lo, hi = self._lu
        lo[:nx] = hi[:nx] = -np.asarray(x0, dtype=float)
        lo[nx:nd] = hi[nx:nd] = 0.0 if d is None else np.tile(-(self.b_d @ d), n)
        cmd, rate, a_y = cmd_ref[1:], rate_ref[:n], a_y_ref[1:]
        lo[nd:nd + n], hi[nd:nd + n] = -dmax - cmd, dmax - cmd
        lo[nd + n:nd + 2 * n], hi[nd + n:nd + 2 * n] = -rmax - rate, rmax - rate
        hi[nd + 5 * n:nd + 6 * n] = amax - a_y
        lo[nd + 6 * n:nd + 7 * n] = -amax - a_y
        return lo, hi

    def step(self, x0, cmd_ref, rate_ref, a_y_ref, d=None):
        r"""Solve for deviation state ``x0`` and references at steps 0..N.

        Parameters
        ----------
        x0 : array_like
            The deviation state now.
        cmd_ref, rate_ref, a_y_ref : array_like
            The feed-forward's command [rad], rate [rad/s] and :math:`a_y`
            [m/s^2] at steps 0..N.
        d : array_like, optional
            The estimated model error of the four path errors per step (offset-free
            MPC): the prediction is :math:`x_{k+1} = A x_k + B w_k + B_d d`, and the
            cost is on :math:`x_k - x_s` with :math:`x_s` the model's equilibrium
            with this disturbance at :math:`e_y = 0` (:attr:`target`).

        Returns
        -------
        w0 : float
            The first rate deviation [rad/s] (the plan's, or the shifted previous
            plan's when OSQP does not solve).
        info : StepInfo
            Times, iterations, status, slack used, whether :meth:`complete` finished it.
        """
        t0, c0 = time.perf_counter(), time.process_time()
        self.l, self.u = self._bounds(np.asarray(x0, dtype=float), cmd_ref, rate_ref, a_y_ref,
                                      d)
        if d is None:
            self.q_now = self.q
            self.solver.update(l=self.l, u=self.u)
        else:
            x_s = self.target @ d
            q = self.q.copy()
            q[:self.i_w - self.nx] = np.tile(-(self.model.Q @ x_s), self.n)
            q[self.i_w - self.nx:self.i_w] = -(self.p_terminal @ x_s)
            self.q_now = q  # the step's QP, which complete() finishes
            self.solver.update(q=q, l=self.l, u=self.u)
        if self.plan is not None:
            if self.duals is None:
                self.solver.warm_start(x=self._shifted(self.plan))
            else:
                self.solver.warm_start(x=self._shifted(self.plan),
                                       y=self._shifted_duals(self.duals))
        completed, iterations = False, 0
        cold = self.plan is None
        for attempt in range(SOLVE_ATTEMPTS):  # OSQP goes on from its iterate (warm_starting)
            res = self.solver.solve(raise_error=False)
            iterations += int(res.info.iter)
            ok = res.info.status_val == self.solved and np.all(np.isfinite(res.x))
            self.why = None
            if ok:
                self.plan, self.duals = np.array(res.x), np.array(res.y)
                break
            if not (np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.y))) \
                    or res.info.status_val not in self.unfinished:
                break  # infeasible, or not finite: nothing to finish
            if cold and attempt == 0 and res.info.status_val == self.unfinished[0]:
                continue  # a cold start's first iterate is too rough for the active set
            done = self.complete(res.x, res.y)
            if done is not None:
                ok = completed = True
                self.plan, self.duals = done
                break
            if res.info.status_val != self.unfinished[0]:
                break  # only an iteration limit is worth going on from
        elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
        if ok:
            z = self.plan
            status = None
        else:
            status = res.info.status if self.why is None else f"{res.info.status}; {self.why}"
            z = self.plan = (self._shifted(self.plan) if self.plan is not None
                             else np.zeros(self.i_sa + self.n))
        n = self.n
        return float(z[self.i_w]), StepInfo(
            elapsed, cpu, iterations, status, float(z[self.i_sl:self.i_sl + n].max()),
            float(z[self.i_sa:].max()), completed)

    def clip_rate(self, rate: float, cmd: float) -> float:
        """A command rate [rad/s] within the hard bounds exactly (OSQP holds them to eps).

        The rate bound, and the angle bound at the step's end for the command
        ``cmd`` [rad] now; where they conflict (the command already beyond its
        bound) ``rate`` as it is.
        """
        dmax, rmax, _ = self.bounds
        dt = self.options.dt
        lo, hi = max(-rmax, (-dmax - cmd) / dt), min(rmax, (dmax - cmd) / dt)
        return min(max(rate, lo), hi) if lo <= hi else rate

    def iosystem(self, *, name: str = "mpc"):
        r"""The MPC as a discrete-time python-control system, to ``ct.interconnect``.

        The form of ``ct.create_mpc_iosystem``: the inputs are the model's
        states (:attr:`PredictionModel.states`, deviations from the
        feed-forward), the output ``w`` [rad/s] is the first move, the
        command's rate (the model's input), and the states ``w[0]..w[N-1]``
        are the last plan's moves; ``dt`` is the MPC's step. The references
        are zero (a regulator in deviation coordinates), so the hard bounds
        are on the deviations, and the move is clipped to them exactly
        (:meth:`clip_rate`). Each step is one warm-started OSQP solve of
        :meth:`step` (the output and the update of a step share it).

        Returns
        -------
        control.NonlinearIOSystem

        Examples
        --------
        >>> import control as ct, numpy as np
        >>> from lazyveh_ctrl import Vehicle
        >>> from lazyveh_ctrl.mpc import MPCController, MPCOptions, prediction_model
        >>> opts = MPCOptions(horizon=10, dt=0.05)
        >>> model = prediction_model(Vehicle.from_preset("chapter"), 20.0, opts)
        >>> mpc = MPCController(model, opts, np.inf, 0.1, np.inf).iosystem()
        >>> plant = ct.ss(model.A, model.B, np.eye(5), 0, 0.05, inputs="w",
        ...               outputs=model.states, states=model.states, name="errors")
        >>> loop = ct.interconnect([plant, mpc], inputs=[], outputs=model.states + ["w"])
        >>> x0 = np.array([0.1, 0, 0, 0, 0] + [0] * 10)
        >>> res = ct.input_output_response(loop, np.arange(40) * 0.05, 0, x0)
        >>> bool(np.abs(res.outputs[-1]).max() <= 0.1 + 1e-9), bool(abs(res.outputs[0, -1]) < 0.01)
        (True, True)
        """
        import control as ct

        n, zeros = self.n, np.zeros(self.n + 1)
        last = {}

        def solve(t, u):
            # python-control evaluates a step's output for trial inputs too (resolving the
            # interconnection): each (t, u) is solved once, the cache kept for one t
            key = np.asarray(u, dtype=float).tobytes()
            if last.get("t") != float(t):
                last.clear()
                last["t"] = float(t)
            if key not in last:
                x = np.asarray(u, dtype=float)
                w0, _ = self.step(x, zeros, zeros, zeros)
                last[key] = (self.clip_rate(w0, float(self.model.cmd_row @ x)),
                             self.plan[self.i_w:self.i_w + n].copy())
            return last[key]

        def update(t, x, u, params):
            return solve(t, u)[1]

        def output(t, x, u, params):
            return np.array([solve(t, u)[0]])

        return ct.nlsys(update, output, inputs=list(self.model.states), outputs=["w"],
                        states=[f"w[{k}]" for k in range(n)], dt=self.options.dt, name=name)

    def complete(self, z, y, *, max_changes: int = COMPLETION_ROUNDS):
        r"""The QP's solution from an unconverged OSQP iterate, certified by the KKT conditions.

        A primal-dual active-set step, OSQP's own polish carried on: the rows
        the iterate has at a bound or with a multiplier (``|y| > 1e-9``) are
        taken as active, the equality-constrained QP on them is solved (its
        KKT system, regularised by :math:`10^{-9}` and refined), and rows that
        the solution violates are added and rows with a multiplier of the
        wrong sign dropped, at most ``max_changes`` times. A solution is
        returned only when it satisfies the KKT conditions of the convex QP:
        stationarity (by the solve), primal feasibility and the multipliers'
        signs to :data:`KKT_TOL` (relative to the bound's size), so it is the
        QP's optimum.

        Parameters
        ----------
        z, y : ndarray
            OSQP's primal and dual iterate.
        max_changes : int
            Active-set rounds.

        Returns
        -------
        tuple of ndarray or None
            ``(z, y)`` (OSQP's sign convention: y > 0 at an upper bound), or None.
        """
        import scipy.sparse.linalg as spl

        lo, hi = self.l, self.u
        p, a = self._kkt_parts()
        q = getattr(self, "q_now", self.q)
        p_coo = p.tocoo()
        eq = lo == hi
        ax = a @ z
        up = ~eq & ((y > 1e-9) | (ax >= hi - 1e-9))
        down = ~eq & ~up & ((y < -1e-9) | (ax <= lo + 1e-9))
        nz, reg = p.shape[0], 1e-9
        seen = set()
        for _ in range(max_changes):
            key = up.tobytes() + down.tobytes()
            if key in seen:  # the active set cycles: no certificate from this iterate
                self.why = "the active set cycles"
                return None
            seen.add(key)
            act = eq | up | down
            a_act = a[act]
            b = np.where(up, hi, lo)[act]
            a_coo = a_act.tocoo()
            m_act = b.size
            # the KKT matrix [[P, A^T], [A, 0]] as triplets
            rows = np.concatenate([p_coo.row, a_coo.col, nz + a_coo.row])
            cols = np.concatenate([p_coo.col, nz + a_coo.row, a_coo.col])
            vals = np.concatenate([p_coo.data, a_coo.data, a_coo.data])
            rhs = np.concatenate([-q, b])

            def kkt_times(x, a_act=a_act):
                return np.concatenate([p @ x[:nz] + a_act.T @ x[nz:], a_act @ x[:nz]])

            # Ruiz-equilibrated (the weights span 1 to 1e5: unscaled, the regularisation
            # flips a multiplier's sign), regularised, refined to the unregularised system
            size = nz + m_act
            scale = np.ones(size)
            scaled = np.abs(vals)
            for _ in range(5):
                r = np.zeros(size)
                np.maximum.at(r, rows, scaled)
                r = np.sqrt(np.where(r > 0, r, 1.0))
                scale /= r
                scaled = scaled / (r[rows] * r[cols])
            diag = np.arange(size)
            kkt = sp.csc_matrix((np.concatenate([vals * scale[rows] * scale[cols],
                                                 np.where(diag < nz, reg, -reg)]),
                                 (np.concatenate([rows, diag]), np.concatenate([cols, diag]))),
                                shape=(size, size))
            try:
                lu = spl.splu(kkt)
            except RuntimeError:  # singular even regularised
                self.why = "singular KKT system"
                return None
            sol = scale * lu.solve(scale * rhs)
            for _ in range(3):
                sol = sol + scale * lu.solve(scale * (rhs - kkt_times(sol)))
            if not np.all(np.isfinite(sol)):
                self.why = "KKT solve not finite"
                return None
            z_new = sol[:nz]
            lam = np.zeros(a.shape[0])
            lam[act] = sol[nz:]
            ax = a @ z_new
            tol_hi = KKT_TOL * np.maximum(1.0, np.abs(np.where(np.isfinite(hi), hi, 0.0)))
            tol_lo = KKT_TOL * np.maximum(1.0, np.abs(np.where(np.isfinite(lo), lo, 0.0)))
            over, under = ~act & (ax > hi + tol_hi), ~act & (ax < lo - tol_lo)
            tol_dual = KKT_TOL * max(1.0, np.abs(lam).max())
            wrong_up, wrong_down = up & (lam < -tol_dual), down & (lam > tol_dual)
            if not (over.any() or under.any() or wrong_up.any() or wrong_down.any()):
                stationary = p @ z_new + q + a.T @ lam
                if np.abs(stationary).max() > KKT_TOL * max(1.0, np.abs(q).max(),
                                                            np.abs(p @ z_new).max()):
                    self.why = (f"not stationary ({np.abs(stationary).max():.1e}: the active "
                                "rows are dependent)")
                    return None
                return z_new, lam
            up = (up & ~wrong_up) | over
            down = (down & ~wrong_down) | under
        self.why = f"active set not settled in {max_changes} rounds"
        return None

    def _kkt_parts(self):
        """P (full, symmetric) and A (CSR) for :meth:`complete`, built once."""
        if getattr(self, "_kkt", None) is None:
            p = self.solver_p
            self._kkt = ((p + sp.triu(p, 1).T).tocsc(), self.A.tocsr())
        return self._kkt

    def _shifted_duals(self, y):
        """The multipliers one step on, block by block (the last stage's repeated)."""
        n, nx = self.n, self.nx
        out = np.empty_like(y)
        nd = (n + 1) * nx
        out[:nd - nx], out[nd - nx:nd] = y[nx:nd], y[nd - nx:nd]
        rows, shifted = y[nd:].reshape(-1, n), out[nd:].reshape(-1, n)
        shifted[:, :-1], shifted[:, -1] = rows[:, 1:], rows[:, -1]
        return out

    def _shifted(self, z):
        """The plan one step on: every block shifted, the last stage extrapolated."""
        nx, iw = self.nx, self.i_w
        out = np.empty_like(z)
        out[:iw - nx] = z[nx:iw]
        out[iw - nx:iw] = self.model.A @ z[iw - nx:iw]
        rows, shifted = z[iw:].reshape(3, self.n), out[iw:].reshape(3, self.n)
        shifted[:, :-1], shifted[:, -1] = rows[:, 1:], 0.0
        return out


def _plant_rhs(a, b, v, tau):
    def rhs(y, c_del):
        vy, r, _, _, psi, wl = y
        wheel = wl if tau > 0 else c_del
        return np.array([a[0, 0] * vy + a[0, 1] * r + b[0] * wheel,
                         a[1, 0] * vy + a[1, 1] * r + b[1] * wheel,
                         v * math.cos(psi) - vy * math.sin(psi),
                         v * math.sin(psi) + vy * math.cos(psi),
                         r,
                         (c_del - wl) / tau if tau > 0 else 0.0])
    return rhs


def follow_mpc(vehicle: Vehicle, road, v_x, options, plant: Vehicle | None = None):
    r"""A road-following run with the MPC as feedback (``follow_road(..., feedback='mpc')``).

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model (feed-forward and prediction model).
    road : Road
    v_x : float or SpeedProfile
        Constant speed [m/s], or the speed along the road.
    options : FollowOptions
        With ``feedback='mpc'``; ``options.mpc`` (default ``MPCOptions()``).
        ``options.limits``' ``delta_max``, ``delta_rate_max`` (and the actuator's,
        the tighter) are the hard bounds on the command; ``a_y_max`` the soft
        one unless ``MPCOptions.a_y_max`` is given.
    plant : Vehicle, optional
        The simulated car (linear tire); default ``vehicle``.

    Returns
    -------
    FollowResult
        On the run's grid (``options.dt``, a whole number of samples per MPC
        step :math:`\Delta t`: the plant between the MPC's moves, the command a
        ramp), with ``mpc`` the
        :class:`MPCReport`.

    Raises
    ------
    OptionError
        A plant sequence or a saturating plant (not supported), an actuator
        delay that is not a whole number of steps, a banked road (no road
        roll in the MPC's loop).
    """
    from .feasibility import a_y_limit
    from .follow.result import measure
    from .follow.setup import prepare_follow
    from .simulation import is_saturating
    from .speed_profile import SpeedProfile

    opts = options
    mpc = opts.mpc if opts.mpc is not None else MPCOptions()
    if not isinstance(mpc, MPCOptions):
        raise TypeError(f"mpc must be an MPCOptions or None, got {type(mpc).__name__}")
    profile = v_x if isinstance(v_x, SpeedProfile) else None
    road.check_flat("follow_road(feedback='mpc')")
    plant = plant or vehicle
    if not isinstance(plant, Vehicle) or is_saturating(plant):
        raise OptionError("plant must be one Vehicle with a linear tire with feedback "
                          f"'mpc'; got {plant!r}", argument="plant")
    base = dataclasses.replace(opts, feedback=None, mpc=None, dt=mpc.dt)
    setup = prepare_follow(vehicle, road, v_x, base, plant)
    act = opts.actuator if opts.actuator is not None else plant.actuator
    known = act if opts.compensate and (act.T_d > 0 or act.tau_s > 0) else None
    dt, n = mpc.dt, mpc.horizon
    ratio = _output_steps(dt, opts.dt)
    if profile is None:
        v = setup.v_x
        n_t = int(math.floor(road.length / v / dt + 1e-9)) + 1
        t = np.arange(n_t) * dt
        s_ref, v_t = v * t, np.full(n_t, v)
    else:
        n_t = int(math.floor(float(profile.time(road.length)) / dt + 1e-9)) + 1
        t = np.arange(n_t) * dt
        s_ref = np.minimum(profile.arc_length(t), road.length)
        v_t = np.asarray(profile(s_ref), dtype=float)
    ff = steering.feedforward(vehicle, road, v_x, t, opts.law, lag=opts.lag, actuator=known)
    mat_a, mat_b = state_matrices(vehicle.params, v_t)
    a_y_ff = (mat_a[..., 0, 0] * ff.v_y + (mat_a[..., 0, 1] + v_t) * ff.r
              + mat_b[..., 0] * ff.delta_wheel)

    def held(series):  # the horizon reaches past the road's end: the last value held
        series = np.asarray(series, dtype=float)
        return np.concatenate([series, np.repeat(series[..., -1:], n + 1, axis=-1)], axis=-1)

    cmd_ref, e_ref, a_y_ref = held(ff.delta), held(ff.error_reference(vehicle)), held(a_y_ff)
    wheel_ref = held(ff.delta_wheel)
    rate_ref = np.append(np.diff(cmd_ref) / dt, 0.0)
    known_act = act if not act.ideal else None
    model = prediction_model(vehicle, float(v_t[0]), mpc, known_act)
    lim = opts.limits
    dmax = min(x for x in (lim.delta_max, act.delta_max, np.inf) if x is not None)
    rmax = min(x for x in (lim.delta_rate_max, act.delta_rate_max, np.inf) if x is not None)
    amax = mpc.a_y_max or lim.a_y_max or a_y_limit(plant)[0]
    ctrl = MPCController(model, mpc, dmax if opts.actuator_limits else np.inf,
                         rmax if opts.actuator_limits else np.inf, amax)

    tau, d = act.tau_s, model.delay_steps
    # RK4 steps of at most 5 ms, a whole number per output step of the run's dt
    m_out = max(int(math.ceil(opts.dt / 0.005 - 1e-9)), 1)
    m = ratio * m_out
    h = dt / m
    if profile is None:
        pa, pb = state_matrices(plant.params, v)
        rhs = _plant_rhs(pa, pb, v, tau)
        models = None
    else:
        models, stage = _profile_models(vehicle, held(v_t), mpc, known_act)
        # the plant's speed and matrices at every RK4 stage of every step
        t_stage = (t[:-1, None, None] + h * np.arange(m)[None, :, None]
                   + np.array([0.0, h / 2, h])[None, None, :])
        v_stage = np.asarray(profile(np.minimum(profile.arc_length(t_stage), road.length)),
                             dtype=float)
        a_stage, b_stage = state_matrices(plant.params, v_stage)
    y = np.empty(6)
    y[:5] = setup.initial_states(np.array([plant.params]))[0]
    y[5] = cmd_ref[0]
    n_out = (n_t - 1) * ratio + 1
    states = np.empty((5, n_out))  # on the run's grid, every ratio-th sample an MPC step
    wheel = np.empty(n_out)
    command = np.empty(n_out)
    cmd = np.empty(n_t)
    rates = np.zeros(n_t)
    cmd[0] = cmd_ref[0]
    times, cpu_times, iters, fallbacks, slack, completed = [], [], [], [], [], []
    dist = None if mpc.disturbance_time is None else np.zeros(4)
    lam = 0.0 if dist is None else -math.expm1(-dt / mpc.disturbance_time)
    x_prev, w_prev = None, 0.0
    for k in range(n_t):
        states[:, k * ratio] = y[:5]
        kd = k - d
        c_del = cmd[kd] if kd >= 0 else cmd[0]
        wheel[k * ratio] = y[5] if tau > 0 else c_del
        command[k * ratio] = cmd[k]
        if k == n_t - 1:
            break
        # the deviation state from the plant's path errors (projection) and the history
        # the path errors at the car's foot point on the road (its projection): against the
        # reference point at v_x t, as the LQR kernel measures, the along-track drift of a
        # worn plant in the curves enters the MPC's model, which has no e_x (road 2 at
        # 22 m/s, worn plant: 42 mm against 20 mm by the projection)
        v = v_t[k]
        s_p, e_y, e_psi = _errors(road, y, v, t[k], s_ref[k])
        kappa = float(road.curvature(min(max(s_p, 0.0), road.length)))
        e_dot = v * math.sin(e_psi) + y[0] * math.cos(e_psi)
        if models is not None:  # the horizon's stages at the profile's speeds
            ctrl.schedule(models[k:k + n + 1], stage(float(v_t[min(k + n, n_t - 1)])))
        x = np.zeros(model.A.shape[0])
        x[:4] = np.array([e_y, e_dot, e_psi, y[1] - v * kappa]) - e_ref[:, k]
        ref_del = cmd_ref[kd] if kd >= 0 else cmd_ref[0]
        if tau > 0:
            x[model.i_wheel] = y[5] - wheel_ref[k]
        x[model.i_delayed] = c_del - ref_del
        for j in range(1, d + 1):
            i = model.i_delayed + j
            x[i] = (rates[k - j] - rate_ref[k - j]) if k - j >= 0 else 0.0
        if dist is not None and x_prev is not None:  # the model's one-step error, filtered
            prev = model if models is None else models[k - 1]
            miss = x - prev.A @ x_prev - prev.B[:, 0] * w_prev
            dist += lam * (miss[:4] - dist)
        w_dev, info = ctrl.step(x, cmd_ref[k:k + n + 1], rate_ref[k:k + n + 1],
                                a_y_ref[k:k + n + 1], dist)
        times.append(info.seconds)
        cpu_times.append(info.cpu_seconds)
        iters.append(info.iterations)
        if info.status is not None:
            fallbacks.append((float(t[k]), info.status))
        if info.completed:
            completed.append(float(t[k]))
        for kind, val in (("lane", info.lane_slack), ("a_y", info.a_y_slack)):
            if val > SLACK_TOL:
                slack.append((float(t[k]), kind, val))
        # the hard rate bound exactly (OSQP holds it to its tolerance, about eps),
        # and the angle bound on the next sample, so both hold at every instant
        rates[k] = ctrl.clip_rate(rate_ref[k] + w_dev, cmd[k])
        cmd[k + 1] = cmd[k] + dt * rates[k]
        x_prev, w_prev = x, rates[k] - rate_ref[k]
        w_del = rates[kd] if kd >= 0 else 0.0
        for i in range(m):  # RK4, the delayed command a ramp over the step
            t0 = i * h
            c0, c1, c2 = (c_del + w_del * s for s in (t0, t0 + h / 2, t0 + h))
            if models is None:
                f0 = f1 = f2 = rhs
            else:  # the plant's matrices and speed at the stage's time
                f0, f1, f2 = (_plant_rhs(a_stage[k, i, j], b_stage[k, i, j],
                                         float(v_stage[k, i, j]), tau) for j in range(3))
            k1 = f0(y, c0)
            k2 = f1(y + h / 2 * k1, c1)
            k3 = f1(y + h / 2 * k2, c1)
            k4 = f2(y + h * k3, c2)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            j = i + 1
            if j % m_out == 0 and j < m:  # an output sample inside the MPC step
                o = k * ratio + j // m_out
                states[:, o] = y[:5]
                wheel[o] = y[5] if tau > 0 else c_del + w_del * j * h
                command[o] = cmd[k] + rates[k] * j * h
    if ratio == 1:
        t_out, ff_out, s_out, v_out = t, ff, s_ref, v_t
    else:  # the run's grid: the feed-forward and the reference point there
        t_out = np.arange(n_out) * opts.dt
        ff_out = steering.feedforward(vehicle, road, v_x, t_out, opts.law, lag=opts.lag,
                                      actuator=known)
        if profile is None:
            s_out, v_out = v * t_out, np.full(n_out, v)
        else:
            s_out = np.minimum(profile.arc_length(t_out), road.length)
            v_out = np.asarray(profile(s_out), dtype=float)
    grid = dataclasses.replace(setup, timepts=t_out, feedforward=ff_out, s_ref=s_out,
                               v_x_samples=v_out, options=opts)
    result = measure(grid, [plant], False, np.array([plant.params]), states[None],
                     wheel[None], steer_cmd=command[None])
    report = MPCReport(solve_times=np.array(times), iterations=np.array(iters),
                       fallbacks=fallbacks, slack=slack, completed=completed,
                       cpu_times=np.array(cpu_times))
    return dataclasses.replace(result, mpc=report)


@dataclasses.dataclass(frozen=True)
class MPCRun:
    """A ``sweep('follow', ..., feedback='mpc')`` run: the MPC drives each car alone.

    The kernel's batch cannot host an optimiser, so each car is one
    :func:`follow_mpc` (each record is that of ``follow_road`` on the car).

    Attributes
    ----------
    vehicle : Vehicle
        The controller's model.
    road : Road
    v_x : float
        Speed [m/s].
    options : FollowOptions
        With ``feedback='mpc'``.
    """

    vehicle: Vehicle
    road: object
    v_x: float
    options: object
    #: No closed-loop kernel (``sweep``'s dispatch reads it).
    kernel = None

    def metrics(self, params, names) -> dict:
        """Metric arrays ``names`` of the cars with parameter rows ``params``."""
        out = {k: np.empty(len(params)) for k in names}
        for i, row in enumerate(params):
            res = follow_mpc(self.vehicle, self.road, self.v_x, self.options,
                             Vehicle(*map(float, row)))
            for k in names:
                out[k][i] = float(getattr(res.metrics, k)[0])
        return out


def _output_steps(mpc_dt: float, dt: float) -> int:
    """Output steps ``dt`` [s] per MPC step ``mpc_dt`` [s], or :class:`OptionError`."""
    r = round(mpc_dt / dt)
    if r < 1 or abs(r * dt - mpc_dt) > 1e-9 * mpc_dt:
        raise OptionError(f"mpc dt = {mpc_dt:g} s must be a whole number of the run's "
                          f"steps dt = {dt:g} s (the plant's samples between the MPC's)",
                          argument="mpc dt")
    return int(r)


def _profile_models(vehicle, speeds, options, actuator):
    """Prediction models at ``speeds`` (one per distinct speed) and the terminal costs.

    The terminal cost is the DARE's at the horizon's last speed rounded to
    :data:`TERMINAL_SPEED_STEP` (one DARE per rounded speed).
    """
    tau = 0.0 if actuator is None else actuator.tau_s
    distinct = np.unique(np.asarray(speeds, dtype=float))
    phis = scipy.linalg.expm(np.stack([_continuous(vehicle, float(v), tau)
                                       for v in distinct]) * options.dt)
    cache = {float(v): prediction_model(vehicle, float(v), options, actuator, phi=phi)
             for v, phi in zip(distinct, phis, strict=True)}

    def model_at(v):
        if v not in cache:
            cache[v] = prediction_model(vehicle, v, options, actuator)
        return cache[v]

    models = [cache[float(v)] for v in speeds]
    terminal = {}

    def stage(v):
        key = max(round(v / TERMINAL_SPEED_STEP), 1) * TERMINAL_SPEED_STEP
        if key not in terminal:
            mdl = model_at(float(key))
            terminal[key] = scipy.linalg.solve_discrete_are(mdl.A, mdl.B, mdl.Q,
                                                            np.array([[mdl.r_w]]))
        return terminal[key]

    return models, stage


def _errors(road, y, v, t, s_ref):
    """Arc length, cross-track and heading error of the plant state ``y`` [m, m, rad]."""
    s, e, he = closedloop.track_errors(road.pieces, v, np.array([t]), np.array([y[2]]),
                                       np.array([y[3]]), np.array([y[4]]),
                                       s_ref=np.array([s_ref]))
    return float(s[0]), float(e[0]), float(he[0])
