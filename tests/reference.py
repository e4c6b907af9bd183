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


# -- CommonRoad's single-track drift model through steer steps (identification, issue 22) --
def commonroad_steer_steps(p, speeds, a_y_levels, *, a_x=0.0, hold=3.0, ramp=0.5, dt=0.05):
    """A drive log of CommonRoad's ``vehicle_dynamics_std`` (parameter set ``p``), SI columns.

    At each speed in turn, steer steps to the kinematic steer ``l a_y / v^2`` of each
    level of ``a_y_levels`` [m/s^2] (ramped in ``ramp`` s, held ``hold`` s), by LSODA
    at rtol 1e-8. The speed is held (its dv/dt set to 0, as the chapter assumes after
    eq. 1.14) while the model's longitudinal-acceleration input is ``a_x`` [m/s^2]:
    with ``a_x > 0`` its rear-wheel drive torque ``m R_w a_x`` (the set's T_se = 0), as
    when cruising against a resistance ``m a_x`` along the velocity (a grade, drag).
    Returns the columns of a log (``time, v_x, delta, r, beta``) for ``identify.read_log``.
    """
    from vehiclemodels.init_std import init_std
    from vehiclemodels.vehicle_dynamics_std import vehicle_dynamics_std

    ell = p.a + p.b

    def rhs(t, y, rate):
        f = vehicle_dynamics_std(list(y), [rate, a_x], p)
        f[3] = 0.0
        return f

    times, states, offset = [], [], 0.0
    for v0 in speeds:
        levels = [ell * a / v0**2 for a in a_y_levels]
        x = init_std([0.0, 0.0, levels[0], v0, 0.0, 0.0, 0.0], p)
        t0 = 0.0
        for k in range(len(levels) - 1):
            for length, rate in ((ramp, (levels[k + 1] - levels[k]) / ramp), (hold, 0.0)):
                te = t0 + np.arange(0.0, length - 1e-9, dt)
                sol = solve_ivp(rhs, (t0, t0 + length), x, method="LSODA", args=(rate,),
                                t_eval=np.append(te, t0 + length), rtol=1e-8, atol=1e-10)
                times.append(offset + sol.t[:-1])
                states.append(sol.y[:, :-1])
                x, t0 = sol.y[:, -1], t0 + length
        offset += t0
    y = np.concatenate(states, axis=1)
    v, beta = y[3], y[6]
    return {"time": np.concatenate(times), "v_x": v * np.cos(beta), "delta": y[2], "r": y[5],
            "beta": beta}


def commonroad_handling_slope(p, v0, *, a_x=0.0, a_y=(0.1, 0.25, 0.5, 1.0)):
    """The understeer gradient d(delta - l kappa)/d a_y [rad/(m/s^2)] of CommonRoad's std model.

    The slope of its own handling diagram at small ``a_y`` [m/s^2]: its steady states
    at the speed ``v0`` [m/s] (side slip, steer and the two wheel speeds with every
    derivative 0, by ``scipy.optimize.root``), with the longitudinal input ``a_x`` of
    :func:`commonroad_steer_steps`, and a line through them.
    """
    from scipy.optimize import root
    from vehiclemodels.vehicle_dynamics_std import vehicle_dynamics_std

    ell, scale = p.a + p.b, p.I_y_w / (p.m * 9.81 * p.R_w)
    pts = []
    for a in a_y:
        def residual(z, a=a):
            beta, delta, w_f, w_r = z
            f = vehicle_dynamics_std([0, 0, delta, v0, 0, a / v0, beta, w_f, w_r], [0, a_x], p)
            return [f[6], f[5], f[7] * scale, f[8] * scale]

        sol = root(residual, [0.0, 0.01, v0 / p.R_w, v0 / p.R_w], method="hybr",
                   options={"xtol": 1e-13})
        assert sol.success, sol.message
        beta, delta = sol.x[:2]
        v_x = v0 * np.cos(beta)
        pts.append((a / v0 * v_x, delta - ell * a / v0 / v_x))
    pts = np.array(pts)
    return float(np.polyfit(pts[:, 0], pts[:, 1], 1)[0])
