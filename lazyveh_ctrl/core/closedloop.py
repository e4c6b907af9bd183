r"""Kernels for path following: exact first-order-hold response and a closed loop.

Pure numpy/scipy, SI units.

* :func:`foh_response` simulates a linear system :math:`\dot x = A x + B u`,
  :math:`y = C x + D u` driven by an input that is linear between samples
  (first-order hold), exactly at the samples, by the matrix exponential of
  the augmented generator. It is the discretisation that python-control's
  ``forced_response`` and the fast engine (:mod:`lazyveh_ctrl.core.integrate`)
  use, so a signal computed here and handed to them is exact at the samples.
* :func:`simulate_closed_loop` integrates the nonlinear path model (1.55)
  with a steer law that depends on the state (state feedback on the path
  errors), by the classical fourth-order Runge-Kutta method on a fixed grid,
  vectorised over a batch of plants.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from lazyveh_ctrl.core.model import state_matrices
from lazyveh_ctrl.errors import ManeuverError

__all__ = ["ERROR_STATES", "foh_response", "path_errors", "simulate_closed_loop"]

#: Path-error states fed back, in order (Rajamani, Vehicle Dynamics and Control, Sect. 3.2).
ERROR_STATES = ("e_y", "e_y_dot", "e_psi", "e_psi_dot")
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
    x = np.empty((n, t.size))
    x[:, 0] = np.asarray(x0, dtype=float)
    for k in range(h.size):
        e = maps[key[k]]
        x[:, k + 1] = e[:, :n] @ x[:, k] + e[:, n:n + m] @ u[:, k] + e[:, n + m:] @ slope[:, k]
    return x, c @ x + d @ u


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
    return np.stack(np.broadcast_arrays(e_y, e_y_dot, e_psi, r - v_x * k, e_x))


def simulate_closed_loop(params, timepts, v_x, x0, ref, delta_ff, gain, error_ref=None,
                         *, steer_of_s=None, substeps: int = 2):
    r"""Path model (1.55) under feed-forward plus state feedback, by RK4.

    Parameters
    ----------
    params : array_like, shape (6,) or (n_batch, 6)
        Plant parameters (:data:`lazyveh_ctrl.core.model.PARAM_NAMES`).
    timepts : array_like, shape (n_t,)
        Output grid [s], strictly increasing.
    v_x : float
        Constant forward speed [m/s], > 0.
    x0 : array_like, shape (5,) or (n_batch, 5)
        Initial state ``(v_y, r, X, Y, psi)``.
    ref : callable
        ``ref(t) -> (X_r, Y_r, theta_r, kappa_r)`` for an array of times
        [s]; the reference pose (evaluated exactly, once, at all stage times).
    delta_ff : array_like, shape (n_t,)
        Feed-forward steer [rad] at ``timepts``, linear in between.
    gain : array_like, shape (4,) or (n_batch, 4)
        State-feedback gain on :data:`ERROR_STATES` [rad/m, rad s/m, rad/rad,
        rad s/rad]; zeros for open loop.
    error_ref : array_like, shape (4, n_t), optional
        Wanted error states (the controller model's nominal ones), linear
        between samples; default zero.
    steer_of_s : (array_like, array_like), optional
        ``(s_knots, delta_knots)``: replaces ``delta_ff`` by a feed-forward
        read at the car's own arc length,
        :math:`\delta_{ff} = \delta(s_r + e_x/(1 - \kappa_r e_y))`, linear
        between knots (the static law with the travelled arc length).
    substeps : int
        RK4 steps per interval of ``timepts``.

    Returns
    -------
    states : ndarray, shape (n_batch, 5, n_t)
        ``(v_y, r, X, Y, psi)`` at ``timepts``.
    delta : ndarray, shape (n_batch, n_t)
        Steer [rad] applied at ``timepts``.

    Notes
    -----
    The steer law is :math:`\delta = \delta_{ff}(t) - K(\tilde e - \tilde e_{ref}(t))`
    with :math:`\tilde e` from :func:`path_errors`. The plant is eq. (1.14)
    with eqs. (1.52)-(1.54). RK4's local error is :math:`O(h^5)`; at the
    default 0.01 s grid and two substeps it agrees with a tight
    ``solve_ivp`` to well below a millimetre (``tests/test_follow.py``).
    """
    p = np.atleast_2d(np.asarray(params, dtype=float))
    t = np.asarray(timepts, dtype=float)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ManeuverError("timepts must be a strictly increasing 1-D array of >= 2 times [s]")
    if isinstance(substeps, bool) or int(substeps) != substeps or substeps < 1:
        raise ManeuverError(f"substeps must be an int >= 1, got {substeps!r}")
    x0 = np.atleast_2d(np.asarray(x0, dtype=float))
    k_fb = np.atleast_2d(np.asarray(gain, dtype=float))
    nb = max(p.shape[0], x0.shape[0], k_fb.shape[0])
    a, b = state_matrices(p, float(v_x))
    a, b = np.broadcast_to(a, (nb, 2, 2)), np.broadcast_to(b, (nb, 2))
    k_fb = np.broadcast_to(k_fb, (nb, 4)).T  # (4, nb)
    m = int(substeps)
    # fine grid with m equal steps per interval and the stage midpoints
    frac = np.arange(2 * m) / (2 * m)
    tf = np.append((t[:-1, None] + frac * np.diff(t)[:, None]).ravel(), t[-1])
    x_r, y_r, th_r, k_r = (np.asarray(q, dtype=float) for q in ref(tf))
    dff = np.interp(tf, t, np.asarray(delta_ff, dtype=float))
    if error_ref is None:
        eref = np.zeros((4, tf.size))
    else:
        er = np.asarray(error_ref, dtype=float)
        eref = np.array([np.interp(tf, t, row) for row in er])
    hf = np.diff(tf)[::2] * 2.0

    s_ref = float(v_x) * tf

    def law(x, j):
        e = path_errors(x, v_x, (x_r[j], y_r[j], th_r[j], k_r[j]))
        if steer_of_s is None:
            ff = dff[j]
        else:
            # first-order arc-length offset of the nearest road point (|kappa e_y| << 1)
            ff = np.interp(s_ref[j] + e[4] / (1.0 - k_r[j] * e[0]), *steer_of_s)
        return ff - np.einsum("in,in->n", k_fb, e[:4] - eref[:, j, None])

    def rhs(x, j):
        d = law(x, j)
        v_y, r, _, _, psi = x
        c, s = np.cos(psi), np.sin(psi)
        return np.stack([a[:, 0, 0] * v_y + a[:, 0, 1] * r + b[:, 0] * d,
                         a[:, 1, 0] * v_y + a[:, 1, 1] * r + b[:, 1] * d,
                         v_x * c - v_y * s, v_x * s + v_y * c, r])

    out = np.empty((nb, 5, t.size))
    steer = np.empty((nb, t.size))
    x = np.array(np.broadcast_to(x0.T, (5, nb)))
    out[:, :, 0] = x.T
    steer[:, 0] = law(x, 0)
    for i in range(hf.size):
        j, h = 2 * i, hf[i]
        k1 = rhs(x, j)
        k2 = rhs(x + 0.5 * h * k1, j + 1)
        k3 = rhs(x + 0.5 * h * k2, j + 1)
        k4 = rhs(x + h * k3, j + 2)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if (i + 1) % m == 0:
            n = (i + 1) // m
            out[:, :, n] = x.T
            steer[:, n] = law(x, j + 2)
    return out, steer
