"""Numeric kernels of the linear bicycle model (eqs. 1.7-1.14, 1.69).

Pure numpy. Vehicle parameters travel as an array ``params`` whose last axis
holds, in this order, the fields named in :data:`PARAM_NAMES` (SI units:
kg, m, m, kg m^2, N/rad, N/rad). All functions broadcast over leading axes of
``params`` and over ``v_x``, so one call covers many speeds and many vehicles.

These are hand-written from the chapter's equations on purpose, once: the
speed-free coefficients of eqs. (1.9)-(1.12) (:func:`base_coefficients`), from which the
force coefficients, :math:`P` and :math:`B`, the state matrices and the
lateral acceleration are built. The symbolic layer derives the same
expressions with sympy into :mod:`lazyveh_ctrl.core.derived` and the tests
check that both agree, which gives two independent code paths.
"""

from __future__ import annotations

import numpy as np

from .conventions import PARAM_NAMES  # noqa: F401 (the order of params)

__all__ = [
    "GRAVITY",
    "LINEAR_TIRE_A_Y",
    "base_coefficients",
    "force_coefficients",
    "lateral_acceleration",
    "speed_coefficients",
    "state_matrices",
]

#: Standard gravity used for acceleration limits [m/s^2].
GRAVITY = 9.81
#: Lateral-acceleration bound of the linear tire law that the chapter keeps
#: to, 0.5 g [m/s^2] (Sect. 1.3).
LINEAR_TIRE_A_Y = 0.5 * GRAVITY



def _unpack(params):
    p = np.asarray(params, dtype=float)
    return p[..., 0], p[..., 1], p[..., 2], p[..., 3], p[..., 4], p[..., 5]


def base_coefficients(params):
    r"""The speed-free force coefficients of eqs. (1.9)-(1.12): the one hand-written set.

    Parameters
    ----------
    params : array_like, shape (..., 6)
        Vehicle parameters in the order of :data:`PARAM_NAMES`.

    Returns
    -------
    m, I_z : ndarray
        Mass [kg] and yaw inertia [kg m^2].
    coefficients : tuple of 6 ndarray
        :math:`(C_\beta, C_r v_x, D_\beta, D_r v_x, C_\delta, D_\delta)`
        [N/rad, N m/rad, N m/rad, N m^2/rad, N/rad, N m/rad]: every other
        function of this module, and the fast engine's step derivatives, are
        built from them.
    """
    m, a1, a2, iz, c1, c2 = _unpack(params)
    return m, iz, (-(c1 + c2), -a1 * c1 + a2 * c2, -(a1 * c1 - a2 * c2),
                   -(a1**2 * c1 + a2**2 * c2), c1, a1 * c1)


def force_coefficients(params, v_x):
    r"""Force-system coefficients of eqs. (1.7)-(1.8).

    Parameters
    ----------
    params : array_like, shape (..., 6)
        Vehicle parameters in the order of :data:`PARAM_NAMES`.
    v_x : array_like
        Forward speed [m/s], broadcast against ``params[..., 0]``.

    Returns
    -------
    dict of ndarray
        ``C_r, C_beta, C_delta`` [N s/rad, N/rad, N/rad] and
        ``D_r, D_beta, D_delta`` [N m s/rad, N m/rad, N m/rad].

    Notes
    -----
    .. math::

        C_r = \frac{-a_1 C_{\alpha 1} + a_2 C_{\alpha 2}}{v_x},\quad
        C_\beta = -(C_{\alpha 1} + C_{\alpha 2}),\quad
        C_\delta = C_{\alpha 1}

        D_r = -\frac{a_1^2 C_{\alpha 1} + a_2^2 C_{\alpha 2}}{v_x},\quad
        D_\beta = -(a_1 C_{\alpha 1} - a_2 C_{\alpha 2}),\quad
        D_\delta = a_1 C_{\alpha 1}
    """
    _, _, (c_beta, c_r, d_beta, d_r, c_delta, d_delta) = base_coefficients(params)
    v_x = np.asarray(v_x, dtype=float)
    shape = np.broadcast(c_delta, v_x).shape
    return {
        "C_r": c_r / v_x,
        "C_beta": np.broadcast_to(c_beta, shape),
        "C_delta": np.broadcast_to(c_delta, shape),
        "D_r": d_r / v_x,
        "D_beta": np.broadcast_to(d_beta, shape),
        "D_delta": np.broadcast_to(d_delta, shape),
    }


def speed_coefficients(params):
    r"""The speed-free coefficients of eq. (1.14): :math:`A(v_x)` and :math:`B` from one set.

    Parameters
    ----------
    params : array_like, shape (..., 6)
        Vehicle parameters in the order of :data:`PARAM_NAMES`.

    Returns
    -------
    tuple of 6 ndarray, shape (...,)
        :math:`(P_{11}, P_{12}, P_{21}, P_{22}, B_1, B_2)` with

        .. math::

            A(v_x) = \frac{1}{v_x}\begin{bmatrix} P_{11} & P_{12} \\ P_{21} & P_{22}
            \end{bmatrix} - \begin{bmatrix} 0 & v_x \\ 0 & 0 \end{bmatrix},\qquad
            P = \begin{bmatrix} \frac{C_\beta v_x}{m} & \frac{C_r v_x}{m} \\
            \frac{D_\beta v_x}{I_z} & \frac{D_r v_x}{I_z} \end{bmatrix}

        (:math:`C_\beta, C_r, D_\beta, D_r` of eqs. (1.9)-(1.12) are
        :math:`\propto 1/v_x`, so :math:`P` does not depend on the speed).
        :math:`P_{1j}` and :math:`B_1` are in N/(rad kg), :math:`P_{2j}` and
        :math:`B_2` in N m/(rad kg m^2). A varying speed (the LPV model along
        a speed profile) changes only the :math:`1/v_x` factor and the
        :math:`-v_x` term.
    """
    m, iz, (c_beta, c_r, d_beta, d_r, c_delta, d_delta) = base_coefficients(params)
    return c_beta / m, c_r / m, d_beta / iz, d_r / iz, c_delta / m, d_delta / iz


def state_matrices(params, v_x):
    r"""State and input matrices of eq. (1.14), states ``(v_y, r)``.

    Parameters
    ----------
    params : array_like, shape (..., 6)
        Vehicle parameters in the order of :data:`PARAM_NAMES`.
    v_x : array_like
        Forward speed [m/s].

    Returns
    -------
    A : ndarray, shape (..., 2, 2)
        State matrix: rows :math:`\dot v_y` [m/s^2], :math:`\dot r` [rad/s^2],
        columns ``v_y`` [m/s], ``r`` [rad/s].
    B : ndarray, shape (..., 2)
        Input column for the steer angle delta [rad].

    Notes
    -----
    .. math::

        A = \begin{bmatrix} \frac{C_\beta}{m v_x} & \frac{C_r}{m} - v_x \\
        \frac{D_\beta}{I_z v_x} & \frac{D_r}{I_z} \end{bmatrix},\quad
        B = \begin{bmatrix} \frac{C_\delta}{m} \\ \frac{D_\delta}{I_z}
        \end{bmatrix}
    """
    m, iz, (c_beta, c_r, d_beta, d_r, c_delta, d_delta) = base_coefficients(params)
    v_x = np.asarray(v_x, dtype=float)
    if m.ndim == 0 and v_x.ndim == 0:
        # one vehicle at one speed (an ODE right-hand side): the same float operations
        # on Python floats, at half the cost of numpy's 0-d arrays
        m, iz, v = float(m), float(iz), float(v_x)
        mv, izv = m * v, iz * v
        return (np.array([[float(c_beta) / mv, float(c_r) / mv - v],
                          [float(d_beta) / izv, float(d_r) / izv]]),
                np.array([float(c_delta) / m, float(d_delta) / iz]))
    shape = np.broadcast(m, v_x).shape
    mv, izv = m * v_x, iz * v_x
    a = np.empty(shape + (2, 2))
    a[..., 0, 0] = c_beta / mv
    a[..., 0, 1] = c_r / mv - v_x
    a[..., 1, 0] = d_beta / izv
    a[..., 1, 1] = d_r / izv
    b = np.empty(shape + (2,))
    b[..., 0] = c_delta / m
    b[..., 1] = d_delta / iz
    return a, b


def lateral_acceleration(params, v_x, v_y, r, delta):
    r"""Lateral acceleration of the mass centre, eq. (1.69) [m/s^2].

    .. math::

        a_y = \frac{1}{m}\left(\frac{C_\beta}{v_x} v_y + C_r r
        + C_\delta \delta\right)
    """
    m, _, (c_beta, c_r, _, _, c_delta, _) = base_coefficients(params)
    v_x = np.asarray(v_x, dtype=float)
    return (c_beta * v_y / v_x + c_r * r / v_x + c_delta * delta) / m
