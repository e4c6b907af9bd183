"""Reference models that the tests and the benchmarks share, each written once.

They are the independent paths the package is checked against: the equations
written out from the chapter and integrated by scipy, not by the package's
kernels. The tests import them as ``from reference import ...`` (``tests/``
is on ``sys.path`` under pytest); the benchmarks put ``tests/`` on the path.
"""

import numpy as np
from scipy.integrate import solve_ivp

from lazyveh_ctrl.core.model import state_matrices

#: Standard gravity [m/s^2] of the road roll's term, written here once for the tests.
GRAVITY = 9.81


def global_frame_rhs(a, b, v_x, delta, state, phi=0.0):
    """The linear bicycle with its pose in the global frame, eq. (1.55).

    Parameters
    ----------
    a, b : array_like
        The body-frame state matrix (2, 2) and input vector (2,) of eq. (1.14)
        at the speed ``v_x``.
    v_x : float
        Forward speed [m/s].
    delta : float
        Steer angle [rad].
    state : array_like
        ``(v_y, r, X, Y, psi)`` [m/s, rad/s, m, m, rad]; further entries are ignored.
    phi : float
        Road roll [rad], positive where the road falls to the right: gravity
        along the road plane, ``-g sin(phi)`` on ``dv_y``.

    Returns
    -------
    list of float
        ``(dv_y, dr, dX, dY, dpsi)``: eq. (1.14) for ``(v_y, r)``, eqs.
        (1.52)-(1.54) for the pose.
    """
    v_y, r, _, _, psi = state[:5]
    return [a[0][0] * v_y + a[0][1] * r + b[0] * delta - GRAVITY * np.sin(phi),
            a[1][0] * v_y + a[1][1] * r + b[1] * delta,
            v_x * np.cos(psi) - v_y * np.sin(psi), v_x * np.sin(psi) + v_y * np.cos(psi), r]


def piecewise_dop853(params, t, v_x, delta, x0, phi=None):
    """Eq. (1.55) under piecewise-linear ``v_x(t)`` and ``delta(t)``, by DOP853 at 1e-12.

    Integrated piece by piece between the breakpoints of the inputs (where their
    slopes change), with ``max_step = 0.05`` s: without it DOP853 itself drifts by
    ~1.6e-7 m/s in v_y on a speed ramp (measured against rtol = 1e-13).

    Parameters
    ----------
    params : array_like
        ``(m, a1, a2, I_z, C_alpha1, C_alpha2)`` in SI units.
    t, v_x, delta : ndarray
        The time grid [s] and the inputs on it [m/s, rad].
    x0 : array_like
        Initial ``(v_y, r, X, Y, psi)``.
    phi : ndarray, optional
        Road roll on ``t`` [rad], linear between the samples (default flat).

    Returns
    -------
    ndarray, shape (5, len(t))
        The states on ``t``.
    """

    matrices = {}  # by speed: at a constant speed (a steer ramp) one evaluation serves all

    def rhs(tt, x):
        v = float(np.interp(tt, t, v_x))
        if v not in matrices:
            matrices[v] = state_matrices(params, v)
        roll = 0.0 if phi is None else np.interp(tt, t, phi)
        return global_frame_rhs(*matrices[v], v, np.interp(tt, t, delta), x, roll)

    kinks = np.flatnonzero((np.abs(np.diff(v_x, 2)) > 1e-9) | (np.abs(np.diff(delta, 2)) > 1e-12)
                           | (np.abs(np.diff(np.zeros_like(t) if phi is None else phi, 2))
                              > 1e-12))
    edges = np.unique(np.r_[0, kinks + 1, t.size - 1])
    out = np.empty((5, t.size))
    out[:, 0] = x = np.asarray(x0, dtype=float)
    for i, j in zip(edges[:-1], edges[1:], strict=True):
        sol = solve_ivp(rhs, (t[i], t[j]), x, method="DOP853", rtol=1e-12, atol=1e-12,
                        t_eval=t[i:j + 1], max_step=0.05)
        out[:, i:j + 1] = sol.y
        x = sol.y[:, -1]
    return out
