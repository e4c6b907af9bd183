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

import math
from typing import NamedTuple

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
        Plant parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`).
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
    v = float(v_x)
    a, b = state_matrices(p, v)
    a, b = np.broadcast_to(a, (nb, 2, 2)), np.broadcast_to(b, (nb, 2))
    k_fb = np.broadcast_to(k_fb, (nb, 4))
    x0 = np.broadcast_to(x0, (nb, 5))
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
    stage = _Stages(x_r, y_r, np.cos(th_r), np.sin(th_r), th_r, k_r, v * k_r, dff, eref,
                    np.diff(tf)[::2] * 2.0, float(v) * tf)
    out = np.empty((nb, 5, t.size))
    steer = np.empty((nb, t.size))
    if nb <= _SCALAR_BATCH:
        # a few cars: plain floats beat numpy's per-call overhead on length-1 arrays
        for i in range(nb):
            out[i], steer[i] = _rk4_scalar(a[i], b[i], k_fb[i], x0[i], v, m, stage,
                                           steer_of_s, t.size)
    else:
        out[:], steer[:] = _rk4_batch(a, b, k_fb, x0, v, m, stage, steer_of_s, t.size)
    return out, steer


#: Batches up to this size run car by car on floats (:func:`_rk4_scalar`).
_SCALAR_BATCH = 8


class _Stages(NamedTuple):
    """Reference and feed-forward at every RK4 stage time of the fine grid."""

    x: np.ndarray
    y: np.ndarray
    cos: np.ndarray
    sin: np.ndarray
    theta: np.ndarray
    kappa: np.ndarray
    vk: np.ndarray  # v_x kappa_r, the reference yaw rate
    dff: np.ndarray
    eref: np.ndarray  # (4, n)
    h: np.ndarray  # RK4 step lengths
    s_ref: np.ndarray


def _rk4_scalar(a, b, k, x0, v, m, st, steer_of_s, n_t):
    # the law of _rk4_batch, term by term, on Python floats
    a00, a01, a10, a11 = (float(q) for q in a.ravel())
    b0, b1 = (float(q) for q in b)
    g0, g1, g2, g3 = (float(q) for q in k)
    # every car-independent term of the law in one number per stage
    base = (st.dff + k @ st.eref + g3 * st.vk).tolist()
    xr, yr, cr, sr, thr, vkr = (q.tolist() for q in (st.x, st.y, st.cos, st.sin, st.theta,
                                                      st.vk))
    if steer_of_s is not None:
        kr, sref = st.kappa.tolist(), st.s_ref.tolist()
        fb_ref = (k @ st.eref + g3 * st.vk).tolist()
        knots, values = (np.asarray(q, dtype=float) for q in steer_of_s)
    sin, cos = math.sin, math.cos

    def law(vy, r, big_x, big_y, psi, j):
        dx, dy = big_x - xr[j], big_y - yr[j]
        c, s = cr[j], sr[j]
        ex = dx * c + dy * s
        ey = dy * c - dx * s
        ep = psi - thr[j]
        eyd = v * sin(ep) + vy * cos(ep) - vkr[j] * ex
        fb = g0 * ey + g1 * eyd + g2 * ep + g3 * r
        if steer_of_s is None:
            return base[j] - fb
        ff = float(np.interp(sref[j] + ex / (1.0 - kr[j] * ey), knots, values))
        return ff + fb_ref[j] - fb

    def rhs(vy, r, big_x, big_y, psi, j):
        d = law(vy, r, big_x, big_y, psi, j)
        c, s = cos(psi), sin(psi)
        return (a00 * vy + a01 * r + b0 * d, a10 * vy + a11 * r + b1 * d, v * c - vy * s,
                v * s + vy * c, r, d)

    out = np.empty((5, n_t))
    steer = np.empty(n_t)
    vy, r, big_x, big_y, psi = (float(q) for q in x0)
    out[:, 0] = vy, r, big_x, big_y, psi
    hs = st.h.tolist()
    k1 = rhs(vy, r, big_x, big_y, psi, 0)
    steer[0] = k1[5]
    for i, h in enumerate(hs):
        j = 2 * i
        hh = 0.5 * h
        k2 = rhs(vy + hh * k1[0], r + hh * k1[1], big_x + hh * k1[2], big_y + hh * k1[3],
                 psi + hh * k1[4], j + 1)
        k3 = rhs(vy + hh * k2[0], r + hh * k2[1], big_x + hh * k2[2], big_y + hh * k2[3],
                 psi + hh * k2[4], j + 1)
        k4 = rhs(vy + h * k3[0], r + h * k3[1], big_x + h * k3[2], big_y + h * k3[3],
                 psi + h * k3[4], j + 2)
        h6 = h / 6.0
        vy += h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0])
        r += h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1])
        big_x += h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2])
        big_y += h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3])
        psi += h6 * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4])
        # the first stage of the next step is the law at the end of this one
        k1 = rhs(vy, r, big_x, big_y, psi, j + 2)
        if (i + 1) % m == 0:
            n = (i + 1) // m
            out[:, n] = vy, r, big_x, big_y, psi
            steer[n] = k1[5]
    return out, steer


def _rk4_batch(a, b, k, x0, v, m, st, steer_of_s, n_t):
    nb = a.shape[0]
    a0, a1 = np.ascontiguousarray(a[:, :, 0].T), np.ascontiguousarray(a[:, :, 1].T)  # (2, nb)
    bm = np.ascontiguousarray(b.T)  # (2, nb)
    g0, g1, g2, g3 = (np.ascontiguousarray(q) for q in k.T)
    # car-dependent part of K e_ref + K3 v_x kappa_r: (n, nb)
    fb_ref = st.eref.T @ k.T + st.vk[:, None] * g3[None, :]
    base = st.dff[:, None] + fb_ref
    xr, yr, cr, sr, thr, vkr = (q.tolist() for q in (st.x, st.y, st.cos, st.sin, st.theta,
                                                      st.vk))
    if steer_of_s is not None:
        kr, sref = st.kappa.tolist(), st.s_ref.tolist()
        knots, values = (np.asarray(q, dtype=float) for q in steer_of_s)

    def rhs(x, j, out):
        vy, r, big_x, big_y, psi = x
        dx, dy = big_x - xr[j], big_y - yr[j]
        c, s = cr[j], sr[j]
        ex = dx * c + dy * s
        ey = dy * c - dx * s
        ep = psi - thr[j]
        eyd = v * np.sin(ep) + vy * np.cos(ep) - vkr[j] * ex
        fb = g0 * ey + g1 * eyd + g2 * ep + g3 * r
        if steer_of_s is None:
            d = base[j] - fb
        else:
            d = np.interp(sref[j] + ex / (1.0 - kr[j] * ey), knots, values) + fb_ref[j] - fb
        np.multiply(a0, vy, out=out[:2])
        out[:2] += a1 * r
        out[:2] += bm * d
        c, s = np.cos(psi), np.sin(psi)
        np.subtract(v * c, vy * s, out=out[2])
        np.add(v * s, vy * c, out=out[3])
        out[4] = r
        return d

    out = np.empty((nb, 5, n_t))
    steer = np.empty((nb, n_t))
    x = np.array(x0.T)  # (5, nb)
    out[:, :, 0] = x.T
    k1_, k2_, k3_, k4_ = (np.empty((5, nb)) for _ in range(4))
    y = np.empty((5, nb))
    steer[:, 0] = rhs(x, 0, k1_)
    for i, h in enumerate(st.h.tolist()):
        j = 2 * i
        hh = 0.5 * h
        np.multiply(k1_, hh, out=y)
        y += x
        rhs(y, j + 1, k2_)
        np.multiply(k2_, hh, out=y)
        y += x
        rhs(y, j + 1, k3_)
        np.multiply(k3_, h, out=y)
        y += x
        rhs(y, j + 2, k4_)
        np.add(k2_, k3_, out=y)
        y *= 2.0
        y += k1_
        y += k4_
        y *= h / 6.0
        x += y
        d = rhs(x, j + 2, k1_)
        if (i + 1) % m == 0:
            n = (i + 1) // m
            out[:, :, n] = x.T
            steer[:, n] = d
    return out, steer
