r"""Kernels for path following: exact first-order-hold response and the closed loop.

Pure numpy/scipy, SI units.

* :func:`foh_response` simulates a linear system :math:`\dot x = A x + B u`,
  :math:`y = C x + D u` driven by an input that is linear between samples
  (first-order hold), exactly at the samples, by the matrix exponential of
  the augmented generator. It is the discretisation that python-control's
  ``forced_response`` and the fast engine (:mod:`lazyveh_ctrl.core.integrate`)
  use, so a signal computed here and handed to them is exact at the samples.
* :func:`simulate_closed_loop` and :func:`closed_loop_metrics` integrate the
  nonlinear path model (1.55) under a steer law that depends on the state
  (feed-forward plus state feedback on the path errors) with one kernel: the
  classical fourth-order Runge-Kutta method on a fixed grid, vectorised over
  a batch of plants. :func:`simulate_closed_loop` keeps the time series;
  :func:`closed_loop_metrics` keeps none and accumulates the metrics of
  :class:`FollowMetrics` on the fly, so its memory does not grow with the
  run (the mode for Monte Carlo batches).
* :func:`closed_loop_setup` gathers what a run shares across the plants (the
  grid, the reference and the law at every Runge-Kutta stage, the road at
  the samples), and :func:`track_errors` measures a trajectory against the
  road exactly.

The kernel
----------
The state is written in the frame of the reference point, which moves along
the road at :math:`s_{ref} = v_x t` with heading :math:`\theta_r(t)` and
yaw rate :math:`v_x\kappa_r`: the along- and cross-track offsets of the mass
centre :math:`(e_x, e_y)`, the heading error :math:`e_\psi = \psi -
\theta_r`, and :math:`v_y, r`. Eqs. (1.52)-(1.54) become

.. math::

    \dot e_x = v_x(\cos e_\psi - 1) - v_y\sin e_\psi + v_x\kappa_r e_y,\qquad
    \dot e_y = v_x\sin e_\psi + v_y\cos e_\psi - v_x\kappa_r e_x,\qquad
    \dot e_\psi = r - v_x\kappa_r,

exactly, with eq. (1.14) for :math:`(v_y, r)` (on a banked road plus gravity
along its plane, :math:`-g\sin\phi(s_{ref})` on :math:`\dot v_y`, the road
roll under the reference point at each stage). :math:`\cos e_\psi` and
:math:`\sin e_\psi` are carried as two more states with their exact
derivatives :math:`\mp(\sin, \cos)\,\dot e_\psi`, so that no Runge-Kutta
stage needs trigonometry. The steer law is

.. math::

    \delta = \delta_{ff} - K\,(\tilde e - \tilde e_{ref}),\qquad
    \tilde e = (e_y, \dot e_y, e_\psi, \dot e_\psi)

(:data:`ERROR_STATES`, the path errors of Rajamani, *Vehicle Dynamics and
Control*, Sect. 3.2, as :func:`path_errors` computes them in the global
frame). The global pose at a sample is
:math:`(X, Y) = (X_r, Y_r) + R(\theta_r)(e_x, e_y)`, :math:`\psi = \theta_r
+ e_\psi`.

The law, the dynamics and the scheme are written once. One car runs them on
Python floats (numpy's per-call cost would dominate), a batch on numpy arrays
(with the stages combined as whole arrays); the operations and their order are
the same, and numpy's loops and Python's floats round each alike, so a car's
trajectory does not depend on the batch it runs in, to the last bit.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
from scipy.linalg import expm

from lazyveh_ctrl.core import geometry
from lazyveh_ctrl.core.accel import DEFAULT_KERNEL, check_kernel
from lazyveh_ctrl.core.conventions import finite_or_none
from lazyveh_ctrl.core.integrate import check_internal_steps, rk4
from lazyveh_ctrl.core.model import (
    GRAVITY,
    lateral_acceleration,
    speed_coefficients,
    state_matrices,
)
from lazyveh_ctrl.core.reprs import short_repr
from lazyveh_ctrl.errors import ManeuverError, OperatingPointError, OptionError, check_memory

__all__ = [
    "ERROR_STATES",
    "LOCAL_OFFSET_RANGE",
    "RK4_STABLE_STEP",
    "STAGE_BYTES",
    "ActuatorStages",
    "ClosedLoopSetup",
    "FollowMetrics",
    "actuator_stages",
    "closed_loop_metrics",
    "check_compiled",
    "check_stable_step",
    "closed_loop_setup",
    "fastest_rate",
    "far_errors",
    "foh_response",
    "lpv_response",
    "near_errors",
    "path_errors",
    "simulate_closed_loop",
    "stable_substeps",
    "stage_times",
    "track_errors",
]

#: Path-error states fed back, in order (Rajamani, Vehicle Dynamics and Control, Sect. 3.2).
ERROR_STATES = ("e_y", "e_y_dot", "e_psi", "e_psi_dot")
#: Largest along- and cross-track offset [m] for which :func:`closed_loop_metrics`
#: measures the cross-track error by the local expansion of the road about
#: :math:`s_{ref} = v_x t`; beyond it (and near joins, and at the end) the exact
#: projection is used (beyond it, that of :func:`track_errors`).
LOCAL_OFFSET_RANGE = 2.0
_JOIN_MARGIN = 0.05  # m: samples whose foot point may cross a join are projected exactly
_FAR_BLOCK = 256  # samples whose far points closed_loop_metrics projects in one call
#: Largest RK4 step of the kernel times the fastest rate of the plant's lateral modes
#: under the feedback (:func:`fastest_rate`) [-]: RK4 is stable to 2.785 on the negative
#: real axis and 2.83 on the imaginary one; beyond, a run blows up.
RK4_STABLE_STEP = 2.0
#: Speeds of a speed profile at which :func:`fastest_rate` is probed (and its slowest).
_RATE_PROBES = 33
#: Peak memory of a run per Runge-Kutta stage [bytes]: tracemalloc measured 229 B for a
#: stiff plant on 106 substeps (the setup's stage arrays and the kernel's lists).
STAGE_BYTES = 240
_STEP_QUANTUM = 1e-13


def foh_response(a, b, c, d, timepts, u, x0):
    r"""Exact response of a linear system to a piecewise-linear input.

    Parameters
    ----------
    a, b, c, d : array_like
        State-space matrices, shapes (n, n), (n, m), (p, n), (p, m).
    timepts : array_like, shape (n_t,)
        Strictly increasing sample times [s]; need not be uniform.
    u : array_like, shape (m, n_t) or (n_t,)
        Input samples, linear between samples.
    x0 : array_like, shape (n,)
        Initial state.

    Returns
    -------
    x : ndarray, shape (n, n_t)
        States at the samples.
    y : ndarray, shape (p, n_t)
        Outputs at the samples.

    Notes
    -----
    On a step of length :math:`h` with input slope :math:`\dot u_k`,

    .. math::

        \begin{bmatrix} x_{k+1} \\ u_{k+1} \\ \dot u_k \end{bmatrix}
        = \exp\left(h \begin{bmatrix} A & B & 0 \\ 0 & 0 & I \\ 0 & 0 & 0
        \end{bmatrix}\right)
        \begin{bmatrix} x_k \\ u_k \\ \dot u_k \end{bmatrix},

    exact for an input linear on the step. Exponentials are computed once per
    distinct step length.
    """
    a, b, c, d = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (a, b, c, d))
    t = np.asarray(timepts, dtype=float)
    u = np.atleast_2d(np.asarray(u, dtype=float))
    n, m = b.shape
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ManeuverError("timepts must be a strictly increasing 1-D array of >= 2 times [s]")
    if u.shape != (m, t.size):
        raise ManeuverError(f"u must have shape ({m}, {t.size}), got {u.shape}")
    h = np.diff(t)
    slope = np.diff(u, axis=1) / h
    gen = np.zeros((n + 2 * m, n + 2 * m))
    gen[:n, :n] = a
    gen[:n, n:n + m] = b
    gen[n:n + m, n + m:] = np.eye(m)
    _, first, key = np.unique(np.round(h / _STEP_QUANTUM), return_index=True,
                              return_inverse=True)
    maps = np.array([expm(gen * h[i])[:n] for i in first])
    # the input terms of every step at once; only the state recursion is sequential
    drive = np.einsum("kij,jk->ki", maps[key][:, :, n:], np.vstack([u[:, :-1], slope]))
    phis = list(maps[:, :, :n])
    x = np.empty((t.size, n))
    x[0] = np.asarray(x0, dtype=float)
    xk = x[0]
    for k, q in enumerate(key.tolist()):
        xk = phis[q] @ xk + drive[k]
        x[k + 1] = xk
    x = x.T
    return x, c @ x + d @ u


def lpv_response(params, timepts, v_x, x0, *, delta=None, path_curvature=None, a_x=None,
                 gravity_roll=None):
    r"""Response of the LPV bicycle (1.14) along a speed history, forced or inverted, by RK4.

    Parameters
    ----------
    params : array_like, shape (6,)
        Vehicle parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`).
    timepts : array_like, shape (2 n + 1,)
        Times [s]: the even entries are the output times, each odd entry the
        midpoint of its neighbours (:func:`stage_times` ``(t, 1)``), so that
        every RK4 step reads its inputs at its own stages, exactly.
    v_x : array_like, shape (2 n + 1,)
        Speed :math:`v_x(t)` at ``timepts`` [m/s], > 0.
    x0 : array_like, shape (2,)
        Initial ``(v_y, r)`` [m/s, rad/s].
    delta : array_like, shape (2 n + 1,), optional
        Forced: the steer at ``timepts`` [rad].
    path_curvature : array_like, shape (2 n + 1,), optional
        Inverted: the wanted path curvature :math:`\kappa_p` at ``timepts``
        [1/m]; the steer is solved for, exactly, at every stage.
    a_x : array_like, shape (2 n + 1,), optional
        :math:`\dot v_x` at ``timepts`` [m/s^2] (default 0), for the path
        curvature of a changing speed.
    gravity_roll : array_like, shape (2 n + 1,), optional
        On a banked road :math:`g\sin\phi` at ``timepts`` [m/s^2]: subtracted
        from :math:`\dot v_y` (and so from the path curvature's
        :math:`a_y`, the tires' force over the mass); default a flat road.

    Returns
    -------
    v_y, r, delta : ndarray, shape (n + 1,)
        At the output times ``timepts[::2]`` [m/s, rad/s, rad].

    Notes
    -----
    The state equation is :math:`\dot x = A(v_x(t))x + B\delta` with
    :math:`A` of :func:`lazyveh_ctrl.core.model.speed_coefficients`. The path
    curvature of the mass centre is the course rate over the speed,
    :math:`\kappa_p = (r + \dot\beta)/v_x` with :math:`\beta = v_y/v_x`
    (linear in the states, as the chapter's model), so with eq. (1.69)

    .. math::

        \kappa_p = \frac{a_y - \beta a_x}{v_x^2}
        = \frac{P_{11} v_y + P_{12} r - a_x v_y}{v_x^3} + \frac{B_1}{v_x^2}\delta,

    (:math:`a_y/v_x^2` at a constant speed). The exact inverse of the LPV
    system from :math:`\delta` to :math:`\kappa_p` is :math:`\delta =
    (v_x^2\kappa_p - (P_{11}v_y + P_{12}r - a_x v_y)/v_x)/B_1`, applied at
    every stage: its zero dynamics are the plant's states under that steer.
    At a constant speed it is the inverse of
    :func:`lazyveh_ctrl.steering.path_curvature_tf`. The scheme is the
    package's one RK4, :func:`lazyveh_ctrl.core.integrate.rk4`, on Python
    floats.
    """
    t = np.asarray(timepts, dtype=float)
    if t.ndim != 1 or t.size < 3 or t.size % 2 == 0 or np.any(np.diff(t) <= 0):
        raise ManeuverError("timepts must be an increasing 1-D array of 2 n + 1 >= 3 times [s] "
                            "(output times and midpoints)")
    v = np.asarray(v_x, dtype=float)
    if v.shape != t.shape or not np.all(np.isfinite(v) & (v > 0)):
        raise OperatingPointError(f"v_x must be finite and > 0 m/s with shape {t.shape}")
    if (delta is None) == (path_curvature is None):
        raise ManeuverError("give exactly one of delta and path_curvature")
    u = np.asarray(delta if path_curvature is None else path_curvature, dtype=float)
    if u.shape != t.shape:
        raise ManeuverError(f"delta or path_curvature must have shape {t.shape}, got {u.shape}")
    p00, p01, p10, p11, b0, b1 = (float(q) for q in speed_coefficients(
        np.asarray(params, dtype=float)))
    inverse = path_curvature is not None
    ax = np.zeros(t.size) if a_x is None else np.asarray(a_x, dtype=float)
    if ax.shape != t.shape or not np.all(np.isfinite(ax)):
        raise ManeuverError(f"a_x must be finite m/s^2 with shape {t.shape}")
    vs, us, axs = v.tolist(), u.tolist(), ax.tolist()
    if gravity_roll is not None:
        gr = np.asarray(gravity_roll, dtype=float)
        if gr.shape != t.shape or not np.all(np.isfinite(gr)):
            raise ManeuverError(f"gravity_roll must be finite m/s^2 with shape {t.shape}")
        grs = gr.tolist()

        def rhs(x, j, slot):
            # the same law and plant with gravity along the banked road plane
            vy, r = x
            vj, uj = vs[j], us[j]
            iv = 1.0 / vj
            d = ((vj * vj * uj + grs[j] - (p00 * vy + p01 * r - axs[j] * vy) * iv) / b0
                 if inverse else uj)
            return ((p00 * vy + p01 * r) * iv - vj * r + b0 * d - grs[j],
                    (p10 * vy + p11 * r) * iv + b1 * d), d
    else:
        def rhs(x, j, slot):
            vy, r = x
            vj, uj = vs[j], us[j]
            iv = 1.0 / vj
            d = (vj * vj * uj - (p00 * vy + p01 * r - axs[j] * vy) * iv) / b0 if inverse else uj
            return ((p00 * vy + p01 * r) * iv - vj * r + b0 * d,
                    (p10 * vy + p11 * r) * iv + b1 * d), d

    def stage(x, k, c):
        (x0, x1), (k0, k1) = x, k
        return x0 + k0 * c, x1 + k1 * c

    def advance(x, k1, k2, k3, k4, h6):
        (x0, x1), (a0, a1), (b0, b1), (c0, c1), (d0, d1) = x, k1, k2, k3, k4
        return ((b0 + c0) * 2.0 + a0 + d0) * h6 + x0, ((b1 + c1) * 2.0 + a1 + d1) * h6 + x1

    out = np.empty((3, (t.size + 1) // 2))

    def record(n, x, d):
        out[:, n] = x[0], x[1], d

    rk4(rhs, tuple(float(q) for q in x0), (t[2::2] - t[:-2:2]).tolist(), record,
        stage=stage, advance=advance)
    return out[0], out[1], out[2]


def path_errors(states, v_x, ref):
    r"""Path errors of the car relative to the reference point, Rajamani form.

    Parameters
    ----------
    states : array_like, shape (5, ...)
        ``(v_y, r, X, Y, psi)`` [m/s, rad/s, m, m, rad].
    v_x : float or array_like
        Forward speed [m/s].
    ref : sequence of 4 array_like
        Reference pose ``(X_r, Y_r, theta_r, kappa_r)`` at the reference arc
        length [m, m, rad, 1/m], broadcast against the state components.

    Returns
    -------
    ndarray, shape (5, ...)
        ``e_y, e_y_dot, e_psi, e_psi_dot`` (:data:`ERROR_STATES`) and the
        along-track error ``e_x`` [m].

    Notes
    -----
    With the road frame at the reference point,

    .. math::

        e_x = \Delta X\cos\theta_r + \Delta Y\sin\theta_r,\quad
        e_y = -\Delta X\sin\theta_r + \Delta Y\cos\theta_r,\quad
        e_\psi = \psi - \theta_r

        \dot e_y = v_x\sin e_\psi + v_y\cos e_\psi - v_x\kappa_r e_x,\quad
        \dot e_\psi = r - v_x\kappa_r,

    the exact derivatives along eqs. (1.52)-(1.54) when the reference point
    moves at :math:`\dot s = v_x`.
    """
    v_y, r, x, y, psi = states
    x_r, y_r, th, k = ref
    dx, dy = x - x_r, y - y_r
    c, s = np.cos(th), np.sin(th)
    e_x = dx * c + dy * s
    e_y = -dx * s + dy * c
    e_psi = psi - th
    e_y_dot = v_x * np.sin(e_psi) + v_y * np.cos(e_psi) - v_x * k * e_x
    errors = (e_y, e_y_dot, e_psi, r - v_x * k, e_x)
    if all(np.ndim(q) == 0 for q in errors):  # one point (python-control's output calls)
        return np.array(errors, dtype=float)
    return np.stack(np.broadcast_arrays(*errors))


def fastest_rate(params, v_x, gain=None) -> np.ndarray:
    r"""The fastest rate of the plants' lateral modes under the kernel's feedback [1/s].

    The largest :math:`|\lambda|` of the :math:`(v_y, r)` block of the closed
    loop, :math:`A(v_x) - B\,[K_2, K_4]` (eq. (1.14) with the law's terms in
    :math:`\dot e_y \approx v_y` and :math:`r`; without feedback the plant's
    own fastest pole), at every speed given, the largest over them.

    Parameters
    ----------
    params : array_like, shape (6,) or (n, 6)
        Plant parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`).
    v_x : float or array_like, shape (n_v,)
        Speeds [m/s], > 0.
    gain : array_like, shape (4,) or (n_v, 4), optional
        The feedback gain on :data:`ERROR_STATES` (at each speed); default none.

    Returns
    -------
    ndarray, shape (n,)
        [1/s], one per plant.
    """
    p = _plant_rows(params)
    v = np.atleast_1d(np.asarray(v_x, dtype=float))
    a, b = state_matrices(p[:, None, :], v[None, :])          # (n, n_v, 2, 2), (n, n_v, 2)
    if gain is not None:
        k = np.broadcast_to(np.asarray(gain, dtype=float), (v.size, 4))
        a = a - b[..., :, None] * k[None, :, None, :][..., [1, 3]]
    half = 0.5 * (a[..., 0, 0] + a[..., 1, 1])
    det = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    disc = half * half - det
    rate = np.where(disc >= 0, np.abs(half) + np.sqrt(np.abs(disc)), np.sqrt(np.abs(det)))
    return np.max(rate, axis=1)


def _probe(speeds, gains):
    """The speeds (and gains) of a profile's stages at which its stiffness is probed."""
    if np.ndim(speeds) == 0:
        return speeds, gains
    idx = np.union1d(np.linspace(0, speeds.size - 1, _RATE_PROBES).astype(int),
                     [int(np.argmin(speeds))])
    return speeds[idx], None if gains is None else np.asarray(gains)[idx]


def stable_substeps(params, v_x, gain, timepts, substeps: int, *,
                    actuator: ActuatorStages | None = None) -> int:
    """RK4 steps per output interval for the kernel to be stable on these plants.

    The smallest number, at least ``substeps``, whose steps times
    :func:`fastest_rate` stay within :data:`RK4_STABLE_STEP`.

    Parameters
    ----------
    params : array_like, shape (6,) or (n, 6)
        The plants' (and the controller model's) parameters.
    v_x : float or array_like, shape (n_f,)
        Speed [m/s], or the speed at the stage times (:func:`stage_times`).
    gain : array_like, shape (4,) or (n_f, 4), or None
        The feedback gain.
    timepts : array_like, shape (n_t,)
        Output times [s].
    substeps : int
        The steps asked for, >= 1.
    actuator : ActuatorStages, optional
        Its lag and model rates count too (:meth:`ActuatorStages.fastest_rate`),
        and no step may be longer than its delay.

    Returns
    -------
    int

    Raises
    ------
    ResultSizeError
        The stages would pass the memory limit (:data:`STAGE_BYTES` each,
        :func:`lazyveh_ctrl.errors.check_memory`).
    ManeuverError
        More than :data:`lazyveh_ctrl.core.integrate.MAX_INTERNAL_STEPS` steps
        (:func:`lazyveh_ctrl.core.integrate.check_internal_steps`).
    """
    t = _check_timepts(timepts)
    m = _check_substeps(substeps)
    rate = float(np.max(fastest_rate(params, *_probe(np.asarray(v_x, dtype=float), gain))))
    h = float(np.max(np.diff(t)))
    need = max(m, math.ceil(h * rate / RK4_STABLE_STEP * (1 - 1e-12)))
    if actuator is not None:
        rate = max(rate, actuator.fastest_rate())
        need = max(need, math.ceil(h * rate / RK4_STABLE_STEP * (1 - 1e-12)))
        if actuator.T_d > 0:
            need = max(need, math.ceil(h / actuator.T_d * (1 - 1e-12)))
    n_f = 2.0 * need * (t.size - 1) + 1
    check_memory("the closed-loop kernel's stages", n_f * STAGE_BYTES,
                 f"{n_f:.3g} stages x {STAGE_BYTES} B: {need} RK4 steps per sample for "
                 f"lateral modes at {rate:.3g} 1/s")
    check_internal_steps(need * (t.size - 1.0), rate, h / need, "the closed-loop kernel")
    return int(need)


def check_stable_step(setup: ClosedLoopSetup, params) -> None:
    """Refuse plants on which the kernel's RK4 steps would blow up (:data:`RK4_STABLE_STEP`).

    Parameters
    ----------
    setup : ClosedLoopSetup
        The run.
    params : array_like, shape (6,) or (n, 6)
        The plants.

    Raises
    ------
    ManeuverError
        A plant whose lateral modes under the feedback (:func:`fastest_rate`)
        are too fast for the steps; the message names the plant, the rate, the
        step and the substeps that would do.
    """
    speeds = setup.v_x if setup.v_x_samples is None else setup.v_x_samples
    rate = fastest_rate(params, *_probe(speeds, setup.gain if setup.gains is None
                                        else setup.gains))
    if setup.actuator is not None:  # the lag and the controller's model of the actuator
        rate = np.maximum(rate, setup.actuator.fastest_rate())
    h = float(np.max(setup.steps))
    bad = np.flatnonzero(~(h * rate <= RK4_STABLE_STEP))
    if bad.size:
        i = int(bad[np.argmax(rate[bad])])
        need = math.ceil(setup.substeps * h * float(rate[i]) / RK4_STABLE_STEP)
        raise ManeuverError(
            f"plant {i}'s lateral modes under the feedback reach {float(rate[i]):.3g} 1/s: the "
            f"closed-loop kernel's RK4 steps of {h:.3g} s would blow up (stable up to "
            f"{RK4_STABLE_STEP / float(rate[i]):.3g} s, {need} substeps); prepare the run "
            "with this plant (prepare_follow's plant chooses the substeps)")


def _check_timepts(timepts) -> np.ndarray:
    t = np.asarray(timepts, dtype=float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ManeuverError("timepts must be a finite, strictly increasing 1-D array of >= 2 "
                            "times [s]")
    return t


def _check_substeps(substeps) -> int:
    if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer):
        raise TypeError(f"substeps must be an int, got {type(substeps).__name__}")
    if substeps < 1:
        raise ManeuverError(f"substeps must be >= 1, got {substeps}")
    return int(substeps)


def stage_times(timepts, substeps: int = 2) -> np.ndarray:
    r"""Times of the Runge-Kutta stages of a run on an output grid.

    Parameters
    ----------
    timepts : array_like, shape (n_t,)
        Output times [s], strictly increasing.
    substeps : int
        RK4 steps per interval of ``timepts``, >= 1.

    Returns
    -------
    ndarray, shape (2 substeps (n_t - 1) + 1,)
        Every step's start and midpoint, and the end [s]: step :math:`i`
        runs from ``tf[2 i]`` over its midpoint ``tf[2 i + 1]`` to
        ``tf[2 i + 2]``, so the reference and the law are evaluated once,
        exactly, at every stage.

    Examples
    --------
    >>> stage_times([0.0, 1.0], substeps=2).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    t = _check_timepts(timepts)
    m = _check_substeps(substeps)
    frac = np.arange(2 * m) / (2 * m)
    return np.append((t[:-1, None] + frac * np.diff(t)[:, None]).ravel(), t[-1])


@dataclasses.dataclass(frozen=True, eq=False)
class ActuatorStages:
    r"""The steering actuator on the kernel's stage grid (:func:`actuator_stages`).

    Attributes
    ----------
    T_d : float
        Pure delay [s].
    tau_s : float
        First-order lag [s] (0: none); the lag is the kernel's eighth state.
    delta_max, delta_rate_max : float or None
        Angle [rad] and rate [rad/s] limits (None: none).
    read : tuple of list or None
        ``(i0, w0, i1, w1, pre)`` per stage: the delayed command at stage ``j``
        is ``w0[j] H[i0[j]] + w1[j] H[i1[j]] + pre[j]``, ``H[i]`` the command at
        the start of RK4 step ``i`` (the history, held linearly between the
        steps' starts), ``pre[j]`` the command before the run where the delay
        reads before it (then ``w0 = w1 = 0``; else ``pre = 0``); None without
        a delay.
    history : int
        Length of the ring buffer of ``H`` (the steps the delay reaches back, + 2).
    rest : float or None
        The lag's state at the start [rad]: the command long before the run
        (``before``'s); None: the delayed command at the start.
    rate_steps : list of float or None
        Without a lag, with a rate limit: the largest change of the wheel's
        steer from the start of the RK4 step to each stage [rad] (the limit
        times the time since the step's start); the wheel follows the command
        by at most that, :math:`\delta = \delta_i + \mathrm{sat}(u_s - \delta_i)`.
    model : tuple of ndarray or None
        ``(A_m, B_m, K_m)``: the controller's model of the actuator (its
        states follow :math:`\dot x_m = A_m x_m + B_m\,\delta_{fb}`, driven
        by the feedback steer; the law subtracts :math:`K_m x_m`; ``K_m`` of
        shape (m,), or (n_f, m) per stage along a speed profile); None: none.
    feedforward : ndarray, shape (n_f,) or None
        The feed-forward steer at the stages [rad], with ``model`` (the
        command minus it is the feedback steer).
    windup : tuple of ndarray or None
        ``(A_w, B_w, K_w)``: the anti-windup compensator of the limits
        (:func:`actuator_stages`' ``windup``); None: none.
    integral : tuple or None
        ``(k_i, e_y_ref)``: the LQR's integral action at the stages, shapes (n_f,)
        (:func:`actuator_stages`' ``integral``); None: none.
    """

    T_d: float
    tau_s: float
    delta_max: float | None
    delta_rate_max: float | None
    read: tuple | None
    history: int
    rest: float | None
    rate_steps: list | None
    model: tuple | None
    feedforward: np.ndarray | None
    windup: tuple | None = None
    integral: tuple | None = None

    @property
    def extra_states(self) -> int:
        """States added to the kernel's seven: the lag, the model's, the windup's, the integral."""
        return ((self.tau_s > 0) + (0 if self.model is None else len(self.model[1]))
                + (0 if self.windup is None else len(self.windup[1]))
                + (self.integral is not None))

    def fastest_rate(self) -> float:
        """The fastest rate of the lag, the model's and the anti-windup's loops [1/s] (0: none)."""
        rate = 1.0 / self.tau_s if self.tau_s > 0 else 0.0
        if self.model is not None:
            a, b, k = self.model
            # gains per stage along a speed profile: probed at most 50 of them
            for kj in np.atleast_2d(k)[::max(1, np.atleast_2d(k).shape[0] // 50)]:
                rate = max(rate, float(np.max(np.abs(np.linalg.eigvals(a - np.outer(b, kj))))))
        if self.windup is not None:  # (a stack of them along a speed profile)
            aw = self.windup[0]
            aw = aw[::max(1, aw.shape[0] // 50)] if aw.ndim == 3 else aw
            rate = max(rate, float(np.max(np.abs(np.linalg.eigvals(aw)))))
        return rate


def actuator_stages(timepts, substeps: int, *, T_d: float = 0.0, tau_s: float = 0.0,
                    delta_max=None, delta_rate_max=None, model=None,
                    delta_ff=None, before=None, windup=None, integral=None
                    ) -> ActuatorStages:
    r"""The steering actuator of a closed-loop run on its stage grid.

    Parameters
    ----------
    timepts : array_like, shape (n_t,)
        Output times [s].
    substeps : int
        RK4 steps per output interval; every step must be at most ``T_d`` long.
    T_d, tau_s : float
        Delay and lag [s], finite and >= 0.
    delta_max, delta_rate_max : float or None
        Limits [rad], [rad/s].
    model : (array_like, array_like, array_like), optional
        ``(A_m, B_m, K_m)`` of the controller's actuator model, shapes (m, m),
        (m,), (m,); along a speed profile ``K_m`` at the stages, (n_f, m) (the
        scheduled gain).
    delta_ff : array_like, shape (n_t,), optional
        The feed-forward [rad] at ``timepts`` (linear between), with ``model``.
    before : callable, optional
        ``before(times)``: the command at times < 0 [s] -> [rad], what the
        delay reads before the run (the car drove up to it under the law);
        default the first command, held.
    windup : tuple of array_like, optional
        ``(A_w, B_w, K_w[, K_aw])``, shapes (n, n), (n,), (n,), (n,), n = 4
        (5 with a lag; along a speed profile ``A_w``, ``K_w`` and ``K_aw`` at
        every stage, (n_f, n, n) and (n_f, n)): the model-recovery anti-windup
        of the limits
        (Zaccarian and Teel), for an actuator without delay. Its states
        :math:`x_w` (:data:`ERROR_STATES`' units, then the lag's) follow
        :math:`\dot x_w = A_w x_w + B_w q`, driven by what the limits took
        (:math:`q = \delta - \delta_{cmd}` without a lag, the lag's rate
        with one: 0, to the bit, where they do not bind), and the law adds
        :math:`-K_w x_w`: with :math:`A_w = A - B K_{aw}`, :math:`K_w = K_{aw}
        - K`, the feedback :math:`K` sees :math:`e - x_w`, the path errors the
        unlimited loop would have had, and :math:`K_{aw}` steers the
        difference back (:func:`lazyveh_ctrl.steering.anti_windup`). With
        ``model`` the model's input leaves :math:`-K_{aw} x_w` out. With a
        delay, a fifth ``B_d``: :math:`A_w = A` and the copy gets its own
        command :math:`T_d` late, :math:`\dot x_w = A x_w + B_d\,v(t - T_d) +
        B_w q`, :math:`v = -K_{aw} x_w` (its own history on the grid).
    integral : (float or array_like, array_like), optional
        ``(k_i, e_y_ref)``: integral action, the gain [rad/(m s)] (or its
        values at the stages, shape (n_f,), along a speed profile) on the state
        :math:`x_i = \int (e_y - e_{y,ref})\,dt` [m s] (the last state), and
        the nominal cross-track error at ``timepts`` [m] (linear between);
        the law adds :math:`-k_i x_i`. While a limit binds the integral is
        held (conditional integration).

    Returns
    -------
    ActuatorStages

    Raises
    ------
    ManeuverError
        A step longer than the delay (the delayed command would be read
        from the step being taken), ``model`` without ``delta_ff``, or
        ``windup`` with a delay, or with ``model`` and without ``K_aw``.

    Notes
    -----
    At stage time :math:`t_j` the plant's wheel steer follows

    .. math::

        u = \delta_{cmd}(t_j - T_d),\quad u_s = \mathrm{sat}_{\delta_{max}}(u),\quad
        \dot\delta = \mathrm{sat}_{\dot\delta_{max}}((u_s - \delta)/\tau_s)

    (:math:`\delta = u_s` without a lag), the command history being the law's
    command at each RK4 step's start, held linearly between them and equal to
    the first one before the run; with a delay a whole number of steps long
    the delay is exact on the grid.
    """
    t = _check_timepts(timepts)
    m = _check_substeps(substeps)
    tf = stage_times(t, m)
    read, history = None, 2
    if T_d > 0:
        ts = tf[::2]
        tr = tf - T_d
        i0 = np.clip(np.searchsorted(ts, tr, side="right") - 1, 0, ts.size - 1)
        nxt = np.minimum(i0 + 1, ts.size - 1)
        span = ts[nxt] - ts[i0]
        w = np.where((tr > ts[0]) & (span > 0), (tr - ts[i0]) / np.where(span > 0, span, 1.0),
                     0.0)
        # a read on a step's start (up to rounding) is that start's command alone
        near = 1e-9
        up = w > 1.0 - near
        i0 = np.where(up, nxt, i0)
        w = np.where(up | (w < near), 0.0, w)
        i1 = np.where(w > 0, nxt, i0)
        # stage j reads only the steps started before it: step j // 2 at its own start
        # (the command just recorded), steps before j // 2 at its midpoint and end
        j = np.arange(tf.size)
        allowed = np.where(j % 2 == 1, j // 2, np.maximum(j // 2 - 1, 0))
        if np.any(i1 > allowed):
            raise ManeuverError(
                f"T_d = {T_d:g} s is shorter than the kernel's RK4 step "
                f"{float(np.max(np.diff(ts))):.3g} s: take more substeps (at least "
                f"{math.ceil(float(np.max(np.diff(t))) / T_d)})")
        history = int(np.max(np.arange(tf.size) // 2 - i0)) + 3
        w0, w1 = 1.0 - w, w
        pre = np.zeros(tf.size)
        early = tr < ts[0]
        if before is not None and early.any():
            pre[early] = np.asarray(before(tr[early]), dtype=float)
            w0, w1 = np.where(early, 0.0, w0), np.where(early, 0.0, w1)
        read = (i0.tolist(), w0.tolist(), i1.tolist(), w1.tolist(), pre.tolist())
    ff = None
    if model is not None:
        if delta_ff is None:
            raise ManeuverError("an actuator model needs delta_ff, the feed-forward steer")
        model = tuple(np.asarray(q, dtype=float) for q in model)
        if model[2].ndim == 2 and model[2].shape[0] != tf.size:
            raise ManeuverError(f"the model's gains per stage must have {tf.size} rows, got "
                                f"{model[2].shape[0]}")
        ff = np.interp(tf, t, np.asarray(delta_ff, dtype=float))
    rest = None if before is None else float(np.ravel(before(np.array([-1e9])))[0])
    rate_steps = None
    if delta_rate_max is not None and tau_s == 0:
        # the time from the start of the step each stage belongs to (the end of a step is
        # the start of the next, measured from the step before)
        j = np.arange(tf.size)
        start = tf[np.maximum((j - 1) // 2, 0) * 2]
        rate_steps = (float(delta_rate_max) * (tf - start)).tolist()
    if windup is not None:
        if len(windup) < 4 and (model is not None or T_d > 0):
            raise ManeuverError("the anti-windup compensator needs K_aw with the controller's "
                                "actuator model or a delay")
        if T_d > 0 and (len(windup) < 5 or windup[4] is None):
            raise ManeuverError("the anti-windup compensator with a delay needs B_d, the input "
                                "of its copy of the plant")
        windup = tuple(None if q is None else np.asarray(q, dtype=float) for q in windup)
        if windup[0].ndim == 3 and windup[0].shape[0] != tf.size:
            raise ManeuverError(f"the anti-windup's matrices per stage must be {tf.size}, got "
                                f"{windup[0].shape[0]}")
    if integral is not None:
        k_i = np.asarray(integral[0], dtype=float)
        k_i = np.full(tf.size, float(k_i)) if k_i.ndim == 0 else k_i
        if k_i.shape != tf.shape:
            raise ManeuverError(f"the integral gain must be one number or one per stage "
                                f"{tf.shape}, got {k_i.shape}")
        integral = (k_i, np.interp(tf, t, np.asarray(integral[1], dtype=float)))
    return ActuatorStages(float(T_d), float(tau_s),
                          None if delta_max is None else float(delta_max),
                          None if delta_rate_max is None else float(delta_rate_max),
                          read, history, rest, rate_steps, model, ff, windup, integral)


@dataclasses.dataclass(frozen=True, eq=False)
class ClosedLoopSetup:
    r"""What a closed-loop run shares across the plants of a batch (:func:`closed_loop_setup`).

    Attributes
    ----------
    pieces : lazyveh_ctrl.core.geometry.Pieces
        The road.
    v_x : float
        Constant speed [m/s]; the reference point is at :math:`s_{ref} = v_x t`,
        up to the road's end :math:`L` (the first stage speed along a profile).
    v_x_samples : ndarray, shape (n_f,) or None
        Along a speed profile: :math:`v_x(t)` at the stage times [m/s], the
        plant's speed and the reference point's; None at constant speed.
    gains : ndarray, shape (n_f, 4) or None
        Along a speed profile: the scheduled gain :math:`K(v_x(t))` at the
        stage times; None at constant speed (``gain``).
    s_ref : ndarray, shape (n_t,)
        Arc length of the reference point at the samples [m].
    timepts : ndarray, shape (n_t,)
        Output times [s].
    substeps : int
        RK4 steps per output interval.
    steps : ndarray, shape (substeps (n_t - 1),)
        RK4 step lengths [s].
    gain : ndarray, shape (4,)
        State-feedback gain :math:`K` on :data:`ERROR_STATES` [rad/m, rad s/m,
        rad/rad, rad s/rad] (zeros: open loop).
    yaw_rate_ref : ndarray, shape (n_f,)
        :math:`v_x\kappa_r` at the stage times of :func:`stage_times` [rad/s].
    delta_ref : ndarray, shape (n_f,)
        The part of the steer law that does not depend on the plant, at the
        stage times [rad]: :math:`\delta_{ff} + K\tilde e_{ref} + K_4 v_x
        \kappa_r` (without :math:`\delta_{ff}` when ``delta_of_s`` is set).
    delta_of_s : tuple of ndarray or None
        ``(s_ref, kappa_ref, s_knots, delta_knots)``: the feed-forward read at
        the car's own arc length :math:`s_{ref} + e_x/(1 - \kappa_r e_y)` [m],
        linear between the knots ([m], [rad]); ``s_ref`` and ``kappa_ref`` at
        the stage times.
    road_x, road_y, road_heading, road_kappa, road_rate : ndarray, shape (n_t,)
        The reference pose [m, m, rad] and the road's curvature [1/m] and
        curvature rate [1/m^2] at the samples.
    join_gap : ndarray, shape (n_t,)
        Signed distance from :math:`s_{ref}` to the nearest join [m] (inf
        without joins).
    actuator : ActuatorStages or None
        The steering actuator between the law's command and the plant
        (:func:`actuator_stages`); None: the ideal one, the plant gets the command.
    gravity_roll : ndarray, shape (n_f,), or None
        On a banked road, :math:`g\sin\phi(s_{ref})` at the stage times
        [m/s^2]: subtracted from :math:`\dot v_y`; None on a flat road.
    """

    pieces: geometry.Pieces
    v_x: float
    v_x_samples: np.ndarray | None
    gains: np.ndarray | None
    s_ref: np.ndarray
    timepts: np.ndarray
    substeps: int
    steps: np.ndarray
    gain: np.ndarray
    yaw_rate_ref: np.ndarray
    delta_ref: np.ndarray
    delta_of_s: tuple | None
    road_x: np.ndarray
    road_y: np.ndarray
    road_heading: np.ndarray
    road_kappa: np.ndarray
    road_rate: np.ndarray
    join_gap: np.ndarray
    actuator: ActuatorStages | None = None
    gravity_roll: np.ndarray | None = None

    def __repr__(self) -> str:
        return short_repr(self, "v_x", "timepts", "substeps", "gain",
                          pieces=len(self.pieces.length))


def closed_loop_setup(pieces: geometry.Pieces, v_x, timepts, delta_ff, gain=None,
                      error_ref=None, *, delta_of_s=None, substeps: int = 2,
                      arc_length=None, actuator: ActuatorStages | None = None,
                      roll=None) -> ClosedLoopSetup:
    r"""Gather what a closed-loop run on a road shares across plants.

    Parameters
    ----------
    pieces : lazyveh_ctrl.core.geometry.Pieces
        The road (``Road.pieces``).
    v_x : float or array_like, shape (n_f,)
        Constant speed [m/s], finite and > 0; or, along a speed profile, the
        speed :math:`v_x(t)` at the stage times :func:`stage_times` ``(timepts,
        substeps)`` (then ``arc_length`` is required, and a scheduled ``gain``
        is given at the stage times too).
    timepts : array_like, shape (n_t,)
        Output times [s], strictly increasing; put the kinks of the
        feed-forward and of the road (joins at :math:`s_j/v_x`) on it.
    delta_ff : array_like, shape (n_t,)
        Feed-forward steer [rad] at ``timepts``, linear in between.
    gain : array_like, shape (4,) or (n_f, 4), optional
        State-feedback gain on :data:`ERROR_STATES` [rad/m, rad s/m, rad/rad,
        rad s/rad]; default zeros (open loop). Along a profile it may be
        scheduled: one gain per stage time.
    error_ref : array_like, shape (4, n_t), optional
        Wanted path errors (the controller model's nominal ones), linear
        between samples; default zero.
    delta_of_s : (array_like, array_like), optional
        ``(s_knots, delta_knots)`` [m], [rad]: replaces ``delta_ff`` by a
        feed-forward read at the car's own arc length,
        :math:`\delta_{ff} = \delta(s_{ref} + e_x/(1 - \kappa_r e_y))`, linear
        between knots.
    substeps : int
        RK4 steps per interval of ``timepts``.
    arc_length : array_like, shape (n_f,), optional
        Along a speed profile: the reference point's arc length
        :math:`s_{ref}(t)` at the stage times [m], with :math:`\dot s_{ref} =
        v_x(s_{ref})`.
    actuator : ActuatorStages, optional
        The steering actuator (:func:`actuator_stages` on the same grid);
        default none, the plant gets the command.
    roll : callable, optional
        ``roll(s) -> phi``: the road roll [rad] at arc lengths [m]
        (:meth:`lazyveh_ctrl.roads.Road.roll`), read under the reference point
        at every stage; default a flat road.

    Returns
    -------
    ClosedLoopSetup

    Raises
    ------
    ManeuverError
        Bad ``timepts``, shapes of ``delta_ff``, ``error_ref``, ``gain`` or
        ``arc_length``, or ``substeps < 1``.
    OperatingPointError
        ``v_x`` not finite and > 0.
    TypeError
        ``substeps`` not an int.

    Notes
    -----
    Along a profile the kernel's equations are those of the module
    docstring with :math:`v_x` and :math:`K` replaced by their values at each
    stage, and the plant's :math:`A(v_x(t))` from
    :func:`lazyveh_ctrl.core.model.speed_coefficients`: the LPV model (1.14)
    along :math:`v_x(t)`, which has no :math:`a_x` term.
    """
    t = _check_timepts(timepts)
    m = _check_substeps(substeps)
    tf = stage_times(t, m)
    speeds = np.asarray(v_x, dtype=float)
    varying = speeds.ndim == 1
    if varying:
        if speeds.shape != tf.shape or arc_length is None:
            raise ManeuverError(f"a varying v_x must have the shape {tf.shape} of the stage "
                                f"times, with arc_length, got {speeds.shape}")
        s_f = np.asarray(arc_length, dtype=float)
        if s_f.shape != tf.shape or not np.all(np.isfinite(s_f)):
            raise ManeuverError(f"arc_length must be finite with shape {tf.shape} [m], got "
                                f"{s_f.shape}")
    else:
        if arc_length is not None:
            raise ManeuverError("arc_length goes with a varying v_x only")
        speeds = speeds[()]
    if not np.all(np.isfinite(speeds) & (speeds > 0)):
        raise OperatingPointError(f"v_x must be finite and > 0 m/s, got {v_x!r}")
    v = float(speeds[0]) if varying else float(speeds)
    if not varying:
        # the run ends when the reference point reaches the road's end, t_end = L/v_x; v_x
        # t_end can round past L, where the road's tangent extension has no curvature
        s_f = np.minimum(v * tf, pieces.s0[-1] + pieces.length[-1])
    dff = np.asarray(delta_ff, dtype=float)
    if dff.shape != t.shape:
        raise ManeuverError(f"delta_ff must have shape {t.shape}, got {dff.shape}")
    k = np.zeros(4) if gain is None else np.asarray(gain, dtype=float)
    scheduled = k.ndim == 2
    if k.shape != (4,) and not (varying and k.shape == (tf.size, 4)):
        raise ManeuverError("gain must have shape (4,)"
                            + (f" or ({tf.size}, 4)" if varying else "") + f", got {k.shape}")
    k_f = k if scheduled else np.broadcast_to(k, (tf.size, 4))
    if error_ref is None:
        eref = np.zeros((4, tf.size))
    else:
        er = np.asarray(error_ref, dtype=float)
        if er.shape != (4, t.size):
            raise ManeuverError(f"error_ref must have shape (4, {t.size}), got {er.shape}")
        eref = np.array([np.interp(tf, t, row) for row in er])
    kappa_f = np.asarray(geometry.evaluate(pieces, s_f)[3], dtype=float)
    v_f = speeds if varying else v
    # delta = C_j - K0 e_y - K1 e_y_dot - K2 e_psi - K3 r, every plant-independent term in C_j
    law = None
    if varying:
        feedback_ref = np.einsum("ij,ji->i", k_f, eref) + k_f[:, 3] * v_f * kappa_f
    else:
        feedback_ref = k @ eref + k[3] * v * kappa_f
    if delta_of_s is None:
        delta_ref = np.interp(tf, t, dff) + feedback_ref
    else:
        knots, values = (np.asarray(q, dtype=float) for q in delta_of_s)
        delta_ref = feedback_ref
        law = (s_f, kappa_f, knots, values)
    s_out = s_f[::2 * m]
    x_out, y_out, th_out, k_out = geometry.evaluate(pieces, s_out)
    idx = np.clip(np.searchsorted(pieces.s0, s_out, side="right") - 1, 0, pieces.s0.size - 1)
    joins = pieces.s0[1:]
    if joins.size:
        gaps = joins[None, :] - s_out[:, None]
        join_gap = gaps[np.arange(s_out.size), np.argmin(np.abs(gaps), axis=1)]
    else:
        join_gap = np.full(s_out.size, np.inf)
    return ClosedLoopSetup(
        pieces=pieces, v_x=v, v_x_samples=speeds if varying else None,
        gains=k_f.copy() if varying else None, s_ref=s_out, timepts=t, substeps=m,
        steps=np.diff(tf)[::2] * 2.0, gain=k if not scheduled else k[0],
        yaw_rate_ref=v_f * kappa_f, delta_ref=delta_ref, delta_of_s=law,
        road_x=np.asarray(x_out, dtype=float), road_y=np.asarray(y_out, dtype=float),
        road_heading=np.asarray(th_out, dtype=float), road_kappa=np.asarray(k_out, dtype=float),
        road_rate=np.asarray(pieces.rate[idx], dtype=float), join_gap=join_gap,
        actuator=actuator,
        gravity_roll=None if roll is None else GRAVITY * np.sin(np.asarray(roll(s_f),
                                                                            dtype=float)))


@dataclasses.dataclass(frozen=True)
class FollowMetrics:
    r"""How closely a run followed the road, one value per plant.

    Every field is an ndarray of shape ``(n_traces,)``, for one plant as for a
    batch; :meth:`squeezed` drops the trace axis as python-control's
    ``squeeze`` does.

    Attributes
    ----------
    max_cross_track_error : ndarray
        :math:`\max_t |e|` of the cross-track error [m].
    rms_cross_track_error : ndarray
        :math:`\sqrt{\int e^2\,dt / T}`, trapezoidal on the samples [m].
    final_heading_error : ndarray
        Heading error :math:`\psi - \theta` at the end [rad].
    max_delta : ndarray
        :math:`\max_t |\delta|` [rad].
    max_delta_rate : ndarray
        Largest :math:`|\Delta\delta/\Delta t|` between samples (the steer is
        held linearly) [rad/s].
    max_a_y : ndarray
        :math:`\max_t |a_y|` at the samples, eq. (1.69) [m/s^2].
    """

    max_cross_track_error: np.ndarray
    rms_cross_track_error: np.ndarray
    final_heading_error: np.ndarray
    max_delta: np.ndarray
    max_delta_rate: np.ndarray
    max_a_y: np.ndarray

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, np.atleast_1d(np.asarray(getattr(self, f.name),
                                                                      dtype=float)))

    @classmethod
    def from_series(cls, timepts, cross_track_error, heading_error, delta, a_y) -> FollowMetrics:
        """The metrics of sampled series, shape ``(n_traces, n_t)`` or ``(n_t,)``.

        Parameters
        ----------
        timepts : array_like, shape (n_t,)
            Sample times [s].
        cross_track_error, heading_error, delta, a_y : array_like
            The series [m], [rad], [rad], [m/s^2] at ``timepts``.

        Returns
        -------
        FollowMetrics
        """
        t = np.asarray(timepts, dtype=float)
        e, he, d, ay = (np.atleast_2d(np.asarray(q, dtype=float))
                        for q in (cross_track_error, heading_error, delta, a_y))
        return cls(
            max_cross_track_error=np.max(np.abs(e), axis=-1),
            rms_cross_track_error=np.sqrt(np.trapezoid(e**2, t, axis=-1) / (t[-1] - t[0])),
            final_heading_error=he[:, -1],
            max_delta=np.max(np.abs(d), axis=-1),
            max_delta_rate=np.max(np.abs(np.diff(d, axis=-1) / np.diff(t)), axis=-1),
            max_a_y=np.max(np.abs(ay), axis=-1))

    def __len__(self) -> int:
        return self.max_cross_track_error.size

    def squeezed(self, name: str, squeeze: bool | None = None, multi_trace: bool = True):
        """One metric with python-control's ``squeeze`` rule applied.

        Parameters
        ----------
        name : str
            A field name.
        squeeze : bool or None
            ``True``: a single trace gives its value; ``False``: the array of
            shape ``(n_traces,)``; ``None``: the value for a single-trace run
            (``multi_trace=False``), else the array.
        multi_trace : bool
            Whether the run was a batch.

        Returns
        -------
        numpy.float64 or ndarray
        """
        a = getattr(self, name)
        one = squeeze is True and a.size == 1 or squeeze is None and not multi_trace
        return a[0] if one else a

    def to_dict(self) -> dict:
        """The metrics as JSON numbers (lists, None for inf or nan)."""
        return {f.name: finite_or_none(getattr(self, f.name)) for f in dataclasses.fields(self)}

    def __repr__(self) -> str:
        return short_repr(self, *(f.name for f in dataclasses.fields(self)))


def track_errors(pieces: geometry.Pieces, v_x, timepts, x, y, psi, *, s_ref=None):
    r"""Cross-track and heading errors of a trajectory, by exact projection on the road.

    Parameters
    ----------
    pieces : lazyveh_ctrl.core.geometry.Pieces
        The road.
    v_x : float
        Speed [m/s]; the foot point is searched within 30 m of :math:`v_x t`.
    timepts : array_like, shape (n_t,)
        Times [s].
    s_ref : array_like, shape (n_t,), optional
        The reference point's arc length at ``timepts`` [m] (along a speed
        profile), searched about instead of :math:`v_x t`.
    x, y, psi : array_like, shape (..., n_t)
        Position of the mass centre [m] and heading [rad].

    Returns
    -------
    s, e, heading_error : ndarray, shape (..., n_t)
        Arc length of the nearest road point [m], signed distance from it
        (left positive) [m], and :math:`\psi - \theta(s)` wrapped to
        :math:`[-\pi, \pi)` [rad] (it includes the side slip).
    """
    x = np.asarray(x, dtype=float)
    if s_ref is None:
        s_ref = float(v_x) * np.asarray(timepts, dtype=float)
    s, e, th = geometry.project_near(pieces, x, y, np.broadcast_to(s_ref, x.shape))
    return s, e, geometry.wrap_angle(np.asarray(psi) - th)


def _local_offset(e_x, e_y, kappa, rate):
    r"""Lateral offset of a point from the road point near :math:`s_{ref} + e_x`.

    The road about :math:`s_{ref}` is :math:`\theta(\sigma) = \kappa\sigma +
    c\sigma^2/2` (exact inside a piece); its position is the Taylor series of
    the Fresnel integrals to fifth order in :math:`\theta`. The offset is
    stationary in :math:`\sigma` at the foot point, so one Newton step from
    :math:`\sigma = e_x` makes the offset at the new point exact to
    :math:`O(\kappa\,\Delta\sigma^2)`.
    """
    s = e_x
    for newton in (True, False):
        th = s * (kappa + 0.5 * rate * s)
        s2 = s * s
        k2 = kappa * kappa
        x = s - s2 * s * (k2 / 6.0 + kappa * rate * s / 8.0 + rate * rate * s2 / 40.0
                          - k2 * k2 * s2 / 120.0)
        y = s2 * (kappa / 2.0 + rate * s / 6.0 - k2 * kappa * s2 / 24.0
                  - k2 * rate * s2 * s / 20.0)
        ct, st = np.cos(th), np.sin(th)
        dx, dy = e_x - x, e_y - y
        d = dy * ct - dx * st
        if newton:
            f = dx * ct + dy * st
            s = s + f / (1.0 - (kappa + rate * s) * d)
    return d


def _arc_offset(e_x, e_y, kappa):
    r"""Exact lateral offset from a line or an arc of curvature ``kappa`` through the origin.

    The arc of radius :math:`1/\kappa` has its centre at :math:`(0, 1/\kappa)` in the road
    frame, so :math:`d = 1/\kappa - \sqrt{e_x^2 + (1/\kappa - e_y)^2}`, written without
    cancellation (and valid for :math:`\kappa = 0`) as

    .. math:: d = \frac{2 e_y - \kappa (e_x^2 + e_y^2)}
                       {1 + \sqrt{(\kappa e_x)^2 + (1 - \kappa e_y)^2}}.
    """
    ke = kappa * e_x
    q = 1.0 - kappa * e_y
    return (2.0 * e_y - kappa * (e_x * e_x + e_y * e_y)) / (1.0 + np.sqrt(ke * ke + q * q))


def _plant_rows(params):
    p = np.atleast_2d(np.asarray(params, dtype=float))
    if p.ndim != 2 or p.shape[1] != 6 or p.shape[0] < 1:
        raise ManeuverError(f"params must have shape (6,) or (n_batch, 6), got "
                            f"{np.shape(params)}")
    return p


def _initial_rows(x0, nb, setup=None):
    x = np.atleast_2d(np.asarray(x0, dtype=float))
    if x.ndim != 2 or x.shape[1] != 5 or x.shape[0] not in (1, nb):
        raise ManeuverError(f"x0 must have shape (5,) or ({nb}, 5) (v_y, r, e_y, e_psi, e_x), "
                            f"got {np.shape(x0)}")
    vy, r, ey, ep, ex = (np.array(np.broadcast_to(q, (nb,))) for q in x.T)
    # the actuator's states (the lag's, set at rest by the kernel; the model's at 0)
    extra = 0 if setup is None or setup.actuator is None else setup.actuator.extra_states
    return [vy, r, ey, ep, ex, np.cos(ep), np.sin(ep)] + [np.zeros(nb) for _ in range(extra)]


@functools.cache
def _float_stage_ops(n: int):
    """``stage`` and ``advance`` of ``n`` states on Python floats, written out.

    The source is generated once per ``n`` (a loop over the rows, or a comprehension
    over ``zip``, costs about three times as much per step); the operations are the batch
    branch's, in its order: ``x + k c`` and ``((k2 + k3) 2 + k1 + k4) h6 + x``.
    """
    rows = range(n)
    xs = ", ".join(f"x{i}" for i in rows)
    src = (f"def stage(x, k, c):\n    {xs}, = x\n    {', '.join(f'k{i}' for i in rows)}, = k\n"
           f"    return ({', '.join(f'x{i} + k{i} * c' for i in rows)},)\n"
           f"def advance(x, k1, k2, k3, k4, h6):\n    {xs}, = x\n"
           + "".join(f"    {', '.join(f'{v}{i}' for i in rows)}, = {k}\n"
                     for v, k in zip("abcd", ("k1", "k2", "k3", "k4"), strict=True))
           + "    return (" + ", ".join(f"((b{i} + c{i}) * 2.0 + a{i} + d{i}) * h6 + x{i}"
                                     for i in rows) + ",)\n")
    scope: dict = {}
    exec(compile(src, f"<closedloop stage ops, {n} states>", "exec"), scope)
    return scope["stage"], scope["advance"]


def _rk4(setup: ClosedLoopSetup, params: np.ndarray, rows, on_sample, plant_rhs=None) -> None:
    r"""The closed-loop RK4 kernel; ``on_sample(n, rows, delta)`` at every output sample.

    ``rows`` are the seven states (v_y, r, e_y, e_psi, e_x, cos e_psi, sin e_psi):
    a list of Python floats for one plant, an array of shape (7, n_batch) for a
    batch. The law and the dynamics are written once, the scheme is
    :func:`lazyveh_ctrl.core.integrate.rk4`; for a batch the first operation of each
    derivative writes into a preallocated row and the stages combine whole arrays,
    for one plant the same operations run on floats.
    Either way every result is the same IEEE operation on the same operands.
    ``plant_rhs(v_y, r, delta, v_x, j)``, if given, replaces eq. (1.14) by a
    plant of its own (a saturating tire), returning :math:`(\dot v_y, \dot r)`
    at stage ``j``.
    """
    check_stable_step(setup, params)  # never a blown-up run
    v = setup.v_x
    batch = isinstance(rows, np.ndarray)
    varying = setup.v_x_samples is not None
    if varying:
        # A(v_x(t)) = P/v_x - [[0, v_x], [0, 0]] at every stage (core.model.speed_coefficients)
        coef = tuple(np.ascontiguousarray(q) for q in speed_coefficients(params))
        p00, p01, p10, p11, b0, b1 = coef if batch else (float(q[0]) for q in coef)
        vs = setup.v_x_samples.tolist()
        ivs = (1.0 / setup.v_x_samples).tolist()
        gs = setup.gains.tolist()
        if batch:
            ca = np.empty((4,) + np.shape(p00))
    else:
        a, b = state_matrices(params, v)
        coef = tuple(np.ascontiguousarray(q) for q in (a[:, 0, 0], a[:, 0, 1], a[:, 1, 0],
                                                        a[:, 1, 1], b[:, 0], b[:, 1]))
        a00, a01, a10, a11, b0, b1 = coef if batch else (float(q[0]) for q in coef)
        fixed = (v, a00, a01, a10, a11, *(float(g) for g in setup.gain))
    vks = setup.yaw_rate_ref.tolist()
    cs = setup.delta_ref.tolist()
    grs = None if setup.gravity_roll is None else setup.gravity_roll.tolist()
    law = setup.delta_of_s
    if law is not None:
        s_f, k_f = law[0].tolist(), law[1].tolist()
        knots, values = law[2], law[3]

        def interp(s):
            return np.interp(s, knots, values) if batch else float(np.interp(s, knots, values))

    act = setup.actuator
    n_rows = len(rows)
    if act is not None:
        lag = act.tau_s > 0
        itau = 1.0 / act.tau_s if lag else 0.0
        dmax, rmax = act.delta_max, act.delta_rate_max
        lag_row = 7
        m_rows = act.extra_states - lag
        steps, start = act.rate_steps, [None]
        if act.model is not None:
            ma, mb, mk = (q.tolist() for q in act.model)
            # the model's gains per stage (a speed profile's schedule), or one set
            mks = mk if act.model[2].ndim == 2 else None
            ffs = act.feedforward.tolist()
        wind, integ = act.windup, act.integral
        if integ is not None:
            m_rows -= 1
            kis, erys = integ[0].tolist(), integ[1].tolist()
            i_row = 7 + act.extra_states - 1
        if wind is not None:
            m_rows -= len(wind[1])
            wa, wb, wk = (q.tolist() for q in wind[:3])
            w_row, n_w = 7 + lag + m_rows, len(wb)
            # along a speed profile A_w, K_w and K_aw at every stage (the schedule's)
            w_staged = wind[0].ndim == 3
            # with the controller's model of the actuator: K_aw, kept out of the model's input
            waw = wind[3].tolist() if len(wind) > 3 and act.model is not None else None
            # with a delay: the compensator's own command -K_aw x_w reaches its copy of the
            # plant T_d late, read from its own history as the command is
            wdel = len(wind) > 4 and wind[4] is not None and act.read is not None
            if wdel:
                wbd, wkaw = wind[4].tolist(), wind[3].tolist()
        if act.read is not None:
            r_i0, r_w0, r_i1, r_w1, r_pre = act.read
            size = act.history
            hist = np.empty((size,) + np.shape(rows[0])) if batch else [0.0] * size
            if wind is not None and wdel:
                hist_w = np.empty((size,) + np.shape(rows[0])) if batch else [0.0] * size

    def actuate(z, d, j, slot, out):
        # the command d through the controller's model, the delay, the lock and the lag:
        # the wheel steer and the command (the model's, the lag's and the anti-windup's
        # derivatives into out)
        if integ is not None:
            d = d - z[i_row] * kis[j]
        if wind is not None:
            xw = z[w_row:w_row + n_w]
            wkj = wk[j] if w_staged else wk
            for i in range(n_w):
                d = d - xw[i] * wkj[i]
        if act.model is not None:
            xm = z[7 + lag:]
            mkj = mk if mks is None else mks[j]
            for i in range(m_rows):
                d = d - xm[i] * mkj[i]
            fb = d - ffs[j]  # the feedback steer drives the model
            if wind is not None and waw is not None:
                # the controller's own output (its model runs as in the loop the limits would
                # not have touched), without the compensator's -K_aw x_w
                wawj = waw[j] if w_staged else waw
                for i in range(n_w):
                    fb = fb + xw[i] * wawj[i]
            for i in range(m_rows):
                acc = fb * mb[i]
                for q in range(m_rows):
                    acc = acc + xm[q] * ma[i][q]
                out[7 + lag + i] = acc
        cmd = d
        if act.read is not None:
            if slot == 0:
                if batch:
                    hist[(j // 2) % size] = d
                else:
                    hist[(j // 2) % size] = d
            u = hist[r_i0[j] % size] * r_w0[j] + hist[r_i1[j] % size] * r_w1[j] + r_pre[j]
        else:
            u = d
        if dmax is not None:
            ul = np.clip(u, -dmax, dmax) if batch else min(max(u, -dmax), dmax)
            short = ul - u  # what the lock took (0.0 where it does not bind)
            u = ul
        else:
            short = 0.0
        if lag:
            wheel = z[lag_row]
            rate = (u - wheel) * itau
            took = 0.0
            if rmax is not None:
                free = rate
                rate = np.clip(rate, -rmax, rmax) if batch else min(max(rate, -rmax), rmax)
                took = rate - free
            if wind is not None or integ is not None:
                # what the limits took from the lag's rate [rad/s] (0.0 where none binds)
                short = short * itau + took
            out[lag_row] = rate
        elif steps is not None:
            # the rate-limited follower over the step: from the wheel at its start
            if j == 0:
                wheel = u
            else:
                lim = steps[j]
                want = u - start[0]
                move = np.clip(want, -lim, lim) if batch else min(max(want, -lim), lim)
                short = short + (move - want)  # and the rate limit
                wheel = start[0] + move
            if slot == 0:
                start[0] = wheel
        else:
            wheel = u
        if wind is not None:
            if wdel:
                wkawj = wkaw[j] if w_staged else wkaw
                v1 = xw[0] * -wkawj[0]
                for i in range(1, n_w):
                    v1 = v1 - xw[i] * wkawj[i]
                if slot == 0:
                    hist_w[(j // 2) % size] = v1
                u_w = hist_w[r_i0[j] % size] * r_w0[j] + hist_w[r_i1[j] % size] * r_w1[j]
            # x_w' = A_w x_w + B_w (what the limits took) [+ B_d (-K_aw x_w)(t - T_d)]: 0 to
            # the bit off the limits
            waj = wa[j] if w_staged else wa
            for i in range(n_w):
                acc = short * wb[i]
                for q in range(n_w):
                    acc = acc + xw[q] * waj[i][q]
                if wdel:
                    acc = acc + u_w * wbd[i]
                out[w_row + i] = acc
        if integ is not None:
            # the integral of the cross-track error, held while a limit binds (conditional
            # integration: no windup of the integral either)
            e = z[2] - erys[j]
            if dmax is not None or rmax is not None:
                e = np.where(short == 0.0, e, 0.0) if batch else (e if short == 0.0 else 0.0)
            out[i_row] = e
        return wheel, cmd

    def rhs(z, j, slot):
        # derivatives of the states (into a buffer of their stage's slot for a batch) and
        # the steer, at stage j
        vy, r, ey, ep, ex, ce, se = z[:7]
        out = bufs[slot]
        vk = vks[j]
        if varying:
            v, iv = vs[j], ivs[j]
            g0, g1, g2, g3 = gs[j]
            if batch:
                a00 = np.multiply(p00, iv, out=ca[0])
                a01 = np.multiply(p01, iv, out=ca[1])
                a01 -= v
                a10 = np.multiply(p10, iv, out=ca[2])
                a11 = np.multiply(p11, iv, out=ca[3])
            else:
                a00, a01, a10, a11 = p00 * iv, p01 * iv - v, p10 * iv, p11 * iv
        else:
            v, a00, a01, a10, a11, g0, g1, g2, g3 = fixed
        if batch:
            w = np.subtract(r, vk, out=out[3])
            eyd = np.multiply(se, v, out=out[2])
            exd = np.subtract(ce, 1.0, out=out[4])
            vyd = np.multiply(a00, vy, out=out[0])
            rd = np.multiply(a10, vy, out=out[1])
            dce = np.multiply(se, w, out=out[5])
            dse = np.multiply(ce, w, out=out[6])
        else:
            w = r - vk
            eyd = se * v
            exd = ce - 1.0
            vyd = a00 * vy
            rd = a10 * vy
            dce = se * w
            dse = ce * w
        dce *= -1.0
        eyd += vy * ce
        eyd -= ex * vk
        exd *= v
        exd -= vy * se
        exd += ey * vk
        d = ey * -g0
        d -= eyd * g1
        d -= ep * g2
        d -= r * g3
        d += cs[j]
        if law is not None:
            d += interp(s_f[j] + ex / (1.0 - k_f[j] * ey))
        extra = d
        if act is not None:
            more = out if batch else [0.0] * n_rows
            d, cmd = actuate(z, d, j, slot, more)
            # the lag's row is overwritten by the next stage: the samples keep a copy
            extra = (d.copy() if batch and lag else d, cmd)
        if plant_rhs is not None:
            vyd, rd = plant_rhs(vy, r, d, v, j)
            if batch:
                out[0][...] = vyd
                out[1][...] = rd
        else:
            vyd += a01 * r
            vyd += b0 * d
            rd += a11 * r
            rd += b1 * d
        if grs is not None:  # gravity along the banked road plane
            if batch:
                out[0] -= grs[j]
            else:
                vyd = vyd - grs[j]
        if batch:
            return out, extra
        if act is not None:
            return (vyd, rd, eyd, w, exd, dce, dse, *more[7:]), extra
        return (vyd, rd, eyd, w, exd, dce, dse), extra

    if batch:
        bufs = [np.empty_like(rows) for _ in range(4)]
        y = np.empty_like(rows)

        def stage(x, k, c):
            np.multiply(k, c, out=y)
            np.add(y, x, out=y)
            return y

        def advance(x, k1, k2, k3, k4, h6):
            np.add(k2, k3, out=y)
            np.multiply(y, 2.0, out=y)
            np.add(y, k1, out=y)
            np.add(y, k4, out=y)
            np.multiply(y, h6, out=y)
            np.add(x, y, out=x)
            return x
    elif n_rows > 7:
        bufs = [None] * 4
        # the batch branch's operations, row by row, written out for the actuator's extra
        # states too (as below for seven)
        stage, advance = _float_stage_ops(n_rows)
    else:
        bufs = [None] * 4

        # written out: a list comprehension over zip costs three times as much per step
        def stage(x, k, c):
            x0, x1, x2, x3, x4, x5, x6 = x
            k0, k1, k2, k3, k4, k5, k6 = k
            return (x0 + k0 * c, x1 + k1 * c, x2 + k2 * c, x3 + k3 * c, x4 + k4 * c,
                    x5 + k5 * c, x6 + k6 * c)

        def advance(x, k1, k2, k3, k4, h6):
            # the operations of the batch branch, in its order, row by row
            x0, x1, x2, x3, x4, x5, x6 = x
            a0, a1, a2, a3, a4, a5, a6 = k1
            b0, b1, b2, b3, b4, b5, b6 = k2
            c0, c1, c2, c3, c4, c5, c6 = k3
            d0, d1, d2, d3, d4, d5, d6 = k4
            return (((b0 + c0) * 2.0 + a0 + d0) * h6 + x0, ((b1 + c1) * 2.0 + a1 + d1) * h6 + x1,
                    ((b2 + c2) * 2.0 + a2 + d2) * h6 + x2, ((b3 + c3) * 2.0 + a3 + d3) * h6 + x3,
                    ((b4 + c4) * 2.0 + a4 + d4) * h6 + x4, ((b5 + c5) * 2.0 + a5 + d5) * h6 + x5,
                    ((b6 + c6) * 2.0 + a6 + d6) * h6 + x6)

    if act is not None and lag:
        # the actuator at rest: the lag's state is the first command, delayed and locked
        # (the command does not depend on it)
        probe = rows.copy() if batch else list(rows)
        _, (_, first) = rhs(probe, 0, 0)
        first = first.copy() if batch else first
        if act.rest is not None:  # the command long before the run
            first = np.full(np.shape(first), act.rest) if batch else act.rest
        elif act.read is not None:  # what the delay reads at the start
            i0, w0, i1, w1, pre = (q[0] for q in act.read)
            first = hist[i0 % size] * w0 + hist[i1 % size] * w1 + pre
            first = first.copy() if batch else first
        if dmax is not None:
            first = np.clip(first, -dmax, dmax) if batch else min(max(first, -dmax), dmax)
        if batch:
            rows[lag_row] = first
        else:
            rows = list(rows)
            rows[lag_row] = first
            rows = tuple(rows)

    # the first stage of a step is the law at the end of the one before
    rk4(rhs, rows, setup.steps.tolist(), on_sample, stage=stage, advance=advance,
        substeps=setup.substeps)


def simulate_closed_loop(setup: ClosedLoopSetup, params, x0, *, plant_rhs=None,
                         commands: bool = False) -> tuple[np.ndarray, ...]:
    r"""Path model (1.55) under feed-forward plus state feedback, by RK4: the time series.

    Parameters
    ----------
    setup : ClosedLoopSetup
        The road, the grid and the law (:func:`closed_loop_setup`).
    params : array_like, shape (6,) or (n_batch, 6)
        Plant parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`).
    x0 : array_like, shape (5,) or (n_batch, 5)
        Initial path errors ``(v_y, r, e_y, e_psi, e_x)`` [m/s, rad/s, m,
        rad, m] relative to the reference point at :math:`t_0`.
    plant_rhs : callable, optional
        ``plant_rhs(v_y, r, delta, v_x, j) -> (dv_y/dt, dr/dt)`` at stage
        ``j`` of :func:`stage_times`: a plant other than eq. (1.14), e.g. a
        saturating tire law (:func:`lazyveh_ctrl.nonlinear.nonlinear_rhs`);
        Python floats for one plant, arrays for a batch.
    commands : bool
        Also return the law's command (before the actuator).

    Returns
    -------
    states : ndarray, shape (n_batch, 5, n_t)
        ``(v_y, r, X, Y, psi)`` at ``setup.timepts`` [m/s, rad/s, m, m, rad].
    delta : ndarray, shape (n_batch, n_t)
        Steer applied at the samples [rad] (the wheel's, after ``setup.actuator``).
    delta_cmd : ndarray, shape (n_batch, n_t)
        With ``commands``: the law's command at the samples [rad].

    Notes
    -----
    The kernel of the module docstring. RK4's local error is
    :math:`O(h^5)`; at the default 0.01 s grid and two substeps it agrees
    with ``control.input_output_response`` on
    :func:`lazyveh_ctrl.steering.closed_loop_system` to below a micrometre
    (``tests/test_follow.py``). One plant runs on Python floats, a batch on
    arrays, with the same result for the same plant.

    Examples
    --------
    >>> import numpy as np
    >>> from lazyveh_ctrl.core import geometry
    >>> line = geometry.chain([100.0], [0.0], [0.0])
    >>> t = np.linspace(0.0, 5.0, 51)
    >>> setup = closed_loop_setup(line, 20.0, t, np.zeros(t.size))
    >>> car = [1000.0, 1.0, 1.5, 1650.0, 60000.0, 60000.0]
    >>> states, delta = simulate_closed_loop(setup, car, np.zeros(5))
    >>> float(states[0, 2, -1]), float(np.max(np.abs(states[0, 3])))
    (100.0, 0.0)
    """
    p = _plant_rows(params)
    nb = p.shape[0]
    rows = _initial_rows(x0, nb, setup)
    n_t = setup.timepts.size
    if nb == 1:
        rows = [float(q[0]) for q in rows]
        rec = np.empty((n_t, 7))
    else:
        rows = np.array(rows)
        rec = np.empty((n_t, 7, nb))

    def record(n, x, d):
        row = rec[n]
        for q in range(5):
            row[q] = x[q]
        # the wheel steer and the command (the same without an actuator)
        row[5], row[6] = d if isinstance(d, tuple) else (d, d)

    _rk4(setup, p, rows, record, plant_rhs)
    rec = rec[:, :, None] if nb == 1 else rec
    vy, r, ey, ep, ex, delta, delta_cmd = (np.ascontiguousarray(rec[:, q].T) for q in range(7))
    c, s = np.cos(setup.road_heading), np.sin(setup.road_heading)
    states = np.stack([vy, r, setup.road_x + ex * c - ey * s, setup.road_y + ex * s + ey * c,
                       setup.road_heading + ep], axis=1)
    if commands:
        return states, delta, delta_cmd
    return states, delta


def near_errors(setup: ClosedLoopSetup, n, e_x, e_y, e_psi):
    """Cross-track and heading errors of plants near the road at output sample(s) ``n``.

    A plant within :data:`LOCAL_OFFSET_RANGE` of the reference point: its foot
    point is within a metre of :math:`s_{ref} + e_x`, found by
    :func:`lazyveh_ctrl.core.geometry.project_near` (near joins and at the
    end, where the local expansion of :func:`closed_loop_metrics` does not hold).

    Parameters
    ----------
    setup : ClosedLoopSetup
        The run.
    n : int or ndarray of int
        Output sample of each point.
    e_x, e_y, e_psi : ndarray
        The plants' offsets [m] and heading errors [rad] in the frame of the
        reference point.

    Returns
    -------
    d, heading_error : ndarray
        Signed cross-track error [m] and heading error [rad].
    """
    th_n = setup.road_heading[n]
    if np.ndim(n) == 0:  # one sample: Python's floats (the batch's numbers to the bit)
        c, s = math.cos(th_n), math.sin(th_n)
    else:
        c, s = np.cos(th_n), np.sin(th_n)
    px = setup.road_x[n] + e_x * c - e_y * s
    py = setup.road_y[n] + e_x * s + e_y * c
    _, d, th = geometry.project_near(setup.pieces, px, py, setup.s_ref[n] + e_x, window=1.0)
    return d, geometry.wrap_angle(e_psi + th_n - th)


def far_errors(setup: ClosedLoopSetup, n, e_x, e_y, e_psi):
    """Cross-track and heading errors of plants off the road at output sample(s) ``n``.

    A plant beyond :data:`LOCAL_OFFSET_RANGE`: ``follow_road``'s measurement
    (:func:`track_errors`: the nearest road point within
    :data:`lazyveh_ctrl.core.geometry.WINDOW` of :math:`s_{ref}`), from the
    offsets in the road frame at :math:`s_{ref}`
    (:func:`lazyveh_ctrl.core.geometry.project_frame`, in closed form where
    that window is one line or arc).

    Parameters
    ----------
    setup : ClosedLoopSetup
        The run.
    n : int or ndarray of int
        Output sample of each point.
    e_x, e_y, e_psi : ndarray
        The plants' offsets [m] and heading errors [rad] in the frame of the
        reference point.

    Returns
    -------
    d, heading_error : ndarray
        Signed cross-track error [m] and heading error [rad].
    """
    th_n = setup.road_heading[n]
    _, d, th = geometry.project_frame(setup.pieces, setup.s_ref[n], e_x, e_y,
                                      frame=(setup.road_x[n], setup.road_y[n], th_n))
    return d, geometry.wrap_angle(th_n + e_psi - th)


def check_compiled(setup: ClosedLoopSetup, kernel, plant_rhs=None) -> str:
    """Check a ``kernel=`` choice for a run of :func:`closed_loop_metrics`.

    Parameters
    ----------
    setup : ClosedLoopSetup
        The run.
    kernel : {"numpy", "numba"}
        The kernel asked for (:func:`lazyveh_ctrl.core.accel.check_kernel`).
    plant_rhs : callable, optional
        The run's plant other than eq. (1.14), if any.

    Returns
    -------
    str
        ``kernel``.

    Raises
    ------
    OptionError
        An unknown ``kernel``, or ``"numba"`` on a run its compiled twin
        does not run: it runs the linear plant (1.14) at a constant speed
        with the ideal actuator and a feed-forward in time (the message names
        what the run has instead).
    KernelUnavailableError
        ``"numba"`` without numba.
    """
    check_kernel(kernel)
    if kernel == "numba":
        why = ("a saturating plant" if plant_rhs is not None else
               "a speed profile" if setup.v_x_samples is not None else
               "a steering actuator" if setup.actuator is not None else
               "a feed-forward read at the car's arc length" if setup.delta_of_s is not None
               else "")
        if why:
            raise OptionError(f"kernel='numba' runs the linear plant at a constant speed with "
                              f"the ideal actuator; this run has {why}: use kernel='numpy'",
                              argument="kernel")
    return kernel


def closed_loop_metrics(setup: ClosedLoopSetup, params, x0, *, plant_rhs=None,
                        plant_a_y=None, kernel: str = DEFAULT_KERNEL) -> FollowMetrics:
    r"""The kernel of :func:`simulate_closed_loop` with the metrics only, no time series.

    Parameters
    ----------
    setup : ClosedLoopSetup
        The road, the grid and the law (:func:`closed_loop_setup`).
    params : array_like, shape (6,) or (n_batch, 6)
        Plant parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`).
    x0 : array_like, shape (5,) or (n_batch, 5)
        Initial path errors ``(v_y, r, e_y, e_psi, e_x)``.
    plant_rhs : callable, optional
        A plant other than eq. (1.14), as :func:`simulate_closed_loop` takes
        it (a saturating tire law).
    plant_a_y : callable, optional
        With ``plant_rhs`` (required there): ``plant_a_y(v_y, r, delta, v_x,
        n)``, the plant's lateral acceleration [m/s^2] at output sample
        ``n`` (a tire law's :math:`(F_{y1} + F_{y2})/m`, eq. 1.10), in place
        of eq. (1.69).
    kernel : {"numpy", "numba"}
        The numpy kernel (the reference and the default), or its compiled
        twin (the ``[fast]`` extra, :mod:`lazyveh_ctrl.core.accel`), which
        agrees with it to round-off (``tests/test_accel.py``: 1e-12) and
        runs the linear plant at a constant speed with the ideal actuator
        and a time-based feed-forward.

    Returns
    -------
    FollowMetrics
        One value per plant; the same as :meth:`FollowMetrics.from_series`
        of :func:`simulate_closed_loop` and :func:`track_errors` to round-off
        (``tests/test_follow.py`` checks 1e-12).

    Raises
    ------
    OptionError
        An unknown ``kernel``, or ``kernel="numba"`` on a run it does not run
        (the message says what the run has).
    KernelUnavailableError
        ``kernel="numba"`` without numba installed.

    Notes
    -----
    Memory is O(n_batch): running maxima, the trapezoidal sum of
    :math:`e^2` and the previous sample. The cross-track error at a sample is
    exact in closed form on lines and arcs (the offset from the circle,
    written without cancellation), by two Newton steps on the local
    clothoid :math:`\theta(\sigma) = \kappa\sigma + c\sigma^2/2` elsewhere,
    and by :func:`lazyveh_ctrl.core.geometry.project_near` near joins and at
    the end (with the heading error). A plant whose along- or cross-track
    offset exceeds :data:`LOCAL_OFFSET_RANGE` (one that leaves the road) is
    measured as :func:`lazyveh_ctrl.follow_road` measures it (:func:`track_errors`:
    the nearest road point within 30 m of :math:`s_{ref}`), by
    :func:`lazyveh_ctrl.core.geometry.project_frame` on its offsets in the road
    frame at :math:`s_{ref}` (in closed form where that window is one line or
    arc); its samples are projected in blocks of 256 samples, one call a
    block. :math:`a_y` is eq. (1.69)
    (:func:`lazyveh_ctrl.core.model.lateral_acceleration`), linear in
    :math:`(v_y, r, \delta)`, evaluated by its coefficients.
    """
    if (plant_rhs is None) != (plant_a_y is None):
        raise TypeError("closed_loop_metrics: give plant_rhs and plant_a_y together")
    if check_compiled(setup, kernel, plant_rhs) == "numba":
        from lazyveh_ctrl.core import _closedloop_numba

        return _closedloop_numba.closed_loop_metrics(setup, params, x0)
    p = _plant_rows(params)
    nb = p.shape[0]
    rows = np.array(_initial_rows(x0, nb, setup))
    t = setup.timepts
    last = t.size - 1
    one, zero = np.ones(nb), np.zeros(nb)
    # a_y = (P11 v_y + P12 r)/v_x + B1 delta (eq. 1.69): the speed enters as 1/v_x only
    if setup.v_x_samples is None:
        ay_vy = lateral_acceleration(p, setup.v_x, one, zero, zero)
        ay_r = lateral_acceleration(p, setup.v_x, zero, one, zero)
    else:
        ay_vy1 = lateral_acceleration(p, 1.0, one, zero, zero)
        ay_r1 = lateral_acceleration(p, 1.0, zero, one, zero)
        v_out = setup.v_x_samples[::2 * setup.substeps].tolist()
    ay_d = lateral_acceleration(p, 1.0, zero, zero, one)

    def local(n, ex, ey, ep):
        return near_errors(setup, n, ex, ey, ep)

    def exact(n, ex, ey, ep):
        return far_errors(setup, n, ex, ey, ep)

    # the far points of _FAR_BLOCK samples are projected in one call: a run whose cars
    # leave the road costs one projection call per block, not per sample; memory stays
    # O(n_batch) (the block's offsets)
    block, far_pts = [], []

    def offset(n, ex, ey, ep):
        ax = np.abs(ex)
        far = (ax > LOCAL_OFFSET_RANGE) | (np.abs(ey) > LOCAL_OFFSET_RANGE)
        if not far.any():
            ex_max = float(np.max(ax))
            if n == last or abs(setup.join_gap[n]) <= ex_max + _JOIN_MARGIN:
                return local(n, ex, ey, ep)
            if setup.road_rate[n] == 0.0:
                return _arc_offset(ex, ey, setup.road_kappa[n]), None
            return _local_offset(ex, ey, setup.road_kappa[n], setup.road_rate[n]), None
        idx, near = np.flatnonzero(far), np.flatnonzero(~far)
        d, he = np.empty(ex.size), np.empty(ex.size)
        if n == last:  # the end, with the heading error: every plant now
            d[idx], he[idx] = exact(n, ex[idx], ey[idx], ep[idx])
            if near.size:
                d[near], he[near] = local(n, ex[near], ey[near], ep[near])
            return d, he
        far_pts.append((len(block), idx, ex[idx], ey[idx], ep[idx]))
        if near.size:
            exn, eyn, epn = ex[near], ey[near], ep[near]
            if abs(setup.join_gap[n]) <= float(np.max(ax[near])) + _JOIN_MARGIN:
                d[near] = local(n, exn, eyn, epn)[0]
            elif setup.road_rate[n] == 0.0:
                d[near] = _arc_offset(exn, eyn, setup.road_kappa[n])
            else:
                d[near] = _local_offset(exn, eyn, setup.road_kappa[n], setup.road_rate[n])
        return d, None

    acc = {}

    def flush():
        # the block's far offsets, then its samples' cross-track terms in order
        if far_pts:
            rows = np.concatenate([np.full(q[1].size, q[0]) for q in far_pts])
            ex, ey, ep = (np.concatenate([q[k] for q in far_pts]) for k in range(2, 5))
            ns = np.array([block[i][0] for i in range(len(block))])[rows]
            d = exact(ns, ex, ey, ep)[0]
            stop = 0  # rows ascend: each sample's far points are one slice of d
            for q in far_pts:
                start, stop = stop, stop + q[1].size
                block[q[0]][1][q[1]] = d[start:stop]
        for n, e_n in block:
            if n == 0:
                acc.update(max_e=np.abs(e_n), sq=np.zeros(nb))
            else:
                np.maximum(acc["max_e"], np.abs(e_n), out=acc["max_e"])
                acc["sq"] += 0.5 * (t[n] - t[n - 1]) * (acc["e"] * acc["e"] + e_n * e_n)
            acc["e"] = e_n
        block.clear()
        far_pts.clear()

    def accumulate(n, x, d):
        if isinstance(d, tuple):  # the wheel steer, after the actuator
            d = d[0]
        vy, r, ey, ep, ex = x[:5]
        if plant_a_y is not None:
            speed = setup.v_x if setup.v_x_samples is None else v_out[n]
            a_y = np.abs(plant_a_y(vy, r, d, speed, n))
        elif setup.v_x_samples is None:
            a_y = np.abs(ay_vy * vy + ay_r * r + ay_d * d)
        else:
            a_y = np.abs((ay_vy1 * vy + ay_r1 * r) / v_out[n] + ay_d * d)
        e_n, he = offset(n, ex, ey, ep)
        if n == 0:
            acc.update(max_d=np.abs(d), max_rate=np.zeros(nb), max_ay=a_y)
        else:
            dt = t[n] - t[n - 1]
            np.maximum(acc["max_d"], np.abs(d), out=acc["max_d"])
            np.maximum(acc["max_rate"], np.abs(d - acc["d"]) / dt, out=acc["max_rate"])
            np.maximum(acc["max_ay"], a_y, out=acc["max_ay"])
        block.append((n, e_n))
        if len(block) == _FAR_BLOCK or n == last:
            flush()
        acc.update(d=d, he=he)

    _rk4(setup, p, rows, accumulate, plant_rhs)
    return FollowMetrics(
        max_cross_track_error=acc["max_e"],
        rms_cross_track_error=np.sqrt(acc["sq"] / (t[-1] - t[0])),
        final_heading_error=acc["he"], max_delta=acc["max_d"],
        max_delta_rate=acc["max_rate"], max_a_y=acc["max_ay"])
