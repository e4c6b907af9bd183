"""Kinematics of turning: the instantaneous centre of rotation (Sect. 1.2).

Pure numpy. Body-frame ICR from side-slip and curvature (eqs. 1.41-1.42),
its global coordinates (eqs. 1.46-1.49), the steady-state ICR of a steer
angle (eqs. 1.78-1.79) and its inverse, and the steady-state ratio
``S_beta / S_kappa`` that fixes the tangent point.

Straight driving (``kappa == 0``, ``delta == 0``) has no ICR: there ``y_0`` is
infinite. These kernels do not raise; they return ``+-inf`` (or ``nan``) there
and leave validation to the systems layer (:mod:`lazyveh_ctrl.maps`).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "body_icr",
    "global_icr",
    "sideslip_curvature",
    "sideslip_curvature_ratio",
    "speed_squared_from_ratio",
    "steady_state_icr",
]


def body_icr(beta, kappa, out=None):
    r"""ICR in the body frame from side-slip and curvature, eqs. (1.41)-(1.42).

    Parameters
    ----------
    beta : array_like
        Side-slip angle [rad].
    kappa : array_like
        Path curvature [1/m]; ``kappa == 0`` gives a non-finite ICR.
    out : tuple of two ndarray, optional
        Arrays of the broadcast shape to write ``x_0, y_0`` into.

    Returns
    -------
    x_0, y_0 : ndarray
        Longitudinal and lateral body coordinates of the ICR [m].

    Notes
    -----
    With :math:`R = 1/\kappa` (signed, > 0 in a left turn):

    .. math:: x_0 = -R\sin\beta,\qquad y_0 = R\cos\beta
    """
    beta = np.asarray(beta, dtype=float)
    kappa = np.asarray(kappa, dtype=float)
    # a curvature so small that 1/kappa overflows is straight driving: inf, as kappa == 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if out is None:
            return -np.sin(beta) / kappa, np.cos(beta) / kappa
        x_0, y_0 = out
        np.negative(np.sin(beta, out=x_0), out=x_0)
        np.divide(x_0, kappa, out=x_0)
        np.divide(np.cos(beta, out=y_0), kappa, out=y_0)
        return x_0, y_0


def global_icr(x_0, y_0, psi, X_C, Y_C, out=None):
    r"""ICR in the global frame, eqs. (1.46)-(1.47).

    Parameters
    ----------
    x_0, y_0 : array_like
        Body-frame ICR [m] (from :func:`body_icr`).
    psi : array_like
        Heading angle [rad].
    X_C, Y_C : array_like
        Global position of the mass centre [m].
    out : tuple of two ndarray, optional
        Arrays of the broadcast shape to write ``X_0, Y_0`` into (not
        ``x_0`` or ``y_0`` themselves).

    Returns
    -------
    X_0, Y_0 : ndarray
        Global coordinates of the ICR [m].

    Notes
    -----
    .. math::

        X_0 = x_0\cos\psi - y_0\sin\psi + X_C,\qquad
        Y_0 = x_0\sin\psi + y_0\cos\psi + Y_C

    With (1.41)-(1.42) substituted these are eqs. (1.48)-(1.49).
    """
    x_0, y_0, psi = (np.asarray(a, dtype=float) for a in (x_0, y_0, psi))
    c, s = np.cos(psi), np.sin(psi)
    if out is None:
        return x_0 * c - y_0 * s + X_C, x_0 * s + y_0 * c + Y_C
    big_x, big_y = out
    # the same operations in the same order, with one temporary
    tmp = np.multiply(y_0, s)
    np.multiply(x_0, c, out=big_x)
    big_x -= tmp
    big_x += X_C
    np.multiply(x_0, s, out=big_y)
    big_y += np.multiply(y_0, c, out=tmp)
    big_y += Y_C
    return big_x, big_y


def steady_state_icr(delta, S_beta, S_kappa):
    r"""Steady-state body-frame ICR of a steer angle, eqs. (1.78)-(1.79).

    Parameters
    ----------
    delta : array_like
        Steer angle [rad].
    S_beta : array_like
        Side-slip response [rad/rad].
    S_kappa : array_like
        Curvature response [1/(m rad)], nonzero.

    Returns
    -------
    x_0, y_0 : ndarray
        Body-frame ICR [m]. ``x_0`` is finite for every ``delta`` (at
        ``delta = 0`` it is the small-steer tangent point
        :math:`-S_\beta/S_\kappa`); ``y_0`` is ``+-inf`` at ``delta = 0``.

    Notes
    -----
    .. math::

        x_0 = -\frac{\sin(\delta S_\beta)}{\delta S_\kappa},\qquad
        y_0 = \frac{\cos(\delta S_\beta)}{\delta S_\kappa}

    ``x_0`` is evaluated as
    :math:`-(S_\beta/S_\kappa)\,\mathrm{sinc}(\delta S_\beta/\pi)`, which has no
    0/0 at zero steer.
    """
    delta, S_beta, S_kappa = (np.asarray(a, dtype=float) for a in (delta, S_beta, S_kappa))
    beta = delta * S_beta
    x_0 = -np.sinc(beta / np.pi) * S_beta / S_kappa
    with np.errstate(divide="ignore"):
        y_0 = np.cos(beta) / (delta * S_kappa)
    return x_0, y_0


def sideslip_curvature(x_0, y_0):
    r"""Side-slip and curvature of a body-frame ICR: (1.41)-(1.42) inverted.

    Parameters
    ----------
    x_0, y_0 : array_like
        Body-frame ICR [m]; ``y_0 == 0`` has no solution with
        :math:`|\beta| < \pi/2` and gives ``nan``.

    Returns
    -------
    beta : ndarray
        Side-slip angle [rad], on the branch :math:`|\beta| < \pi/2`.
    kappa : ndarray
        Signed curvature [1/m], of the sign of ``y_0``.

    Notes
    -----
    With :math:`\cos\beta > 0` the sign of :math:`\kappa` is that of
    :math:`y_0` and :math:`|\kappa| = 1/\sqrt{x_0^2 + y_0^2}`, so

    .. math::

        \beta = \operatorname{atan2}(-x_0\,\mathrm{sgn}\,y_0,\ |y_0|),\qquad
        \kappa = \frac{\mathrm{sgn}\,y_0}{\sqrt{x_0^2 + y_0^2}}
    """
    x_0 = np.asarray(x_0, dtype=float)
    y_0 = np.asarray(y_0, dtype=float)
    sign = np.sign(y_0)
    with np.errstate(divide="ignore", invalid="ignore"):
        beta = np.where(sign == 0, np.nan, np.arctan2(-x_0 * sign, np.abs(y_0)))
        kappa = np.where(sign == 0, np.nan, sign / np.hypot(x_0, y_0))
    return beta, kappa


def _unpack(params):
    p = np.asarray(params, dtype=float)
    return p[..., 0], p[..., 1], p[..., 2], p[..., 5]


def sideslip_curvature_ratio(params, v_x):
    r"""Steady-state ratio :math:`S_\beta/S_\kappa = \beta/\kappa` [m].

    Parameters
    ----------
    params : array_like, shape (..., 6)
        Vehicle parameters in the order of
        :data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`.
    v_x : array_like
        Forward speed [m/s].

    Returns
    -------
    ndarray
        :math:`S_\beta/S_\kappa` [m]; minus it is the small-steer tangent
        point :math:`x_0`.

    Notes
    -----
    In steady state :math:`a_y = v_x^2\kappa`; the moment balance about the
    front axle gives the rear axle force :math:`F_{y2} = m a_1 a_y / l`, and
    the linear tyre :math:`F_{y2} = -C_{\alpha 2}(\beta - a_2\kappa)`. Hence

    .. math:: \frac{S_\beta}{S_\kappa} = a_2 - \frac{m a_1}{l\,C_{\alpha 2}} v_x^2,

    the ratio of (1.23) and (1.40); for the chapter's car
    :math:`-(2 v_x^2 - 450)/300`, eqs. (1.64), (1.66). It is linear in
    :math:`v_x^2`, so the inverse ICR problem has one speed at most.
    """
    m, a1, a2, c2 = _unpack(params)
    v_x = np.asarray(v_x, dtype=float)
    return a2 - m * a1 / ((a1 + a2) * c2) * v_x**2


def speed_squared_from_ratio(params, ratio):
    r"""Squared speed [m^2/s^2] at which :math:`S_\beta/S_\kappa` equals ``ratio``.

    Parameters
    ----------
    params : array_like, shape (..., 6)
        Vehicle parameters.
    ratio : array_like
        Wanted :math:`\beta/\kappa` [m].

    Returns
    -------
    ndarray
        :math:`v_x^2 = (a_2 - \beta/\kappa)\, l C_{\alpha 2}/(m a_1)`, the exact
        inverse of :func:`sideslip_curvature_ratio`; <= 0 when no forward speed
        gives that ratio (tangent point behind the rear axle).
    """
    m, a1, a2, c2 = _unpack(params)
    return (a2 - np.asarray(ratio, dtype=float)) * (a1 + a2) * c2 / (m * a1)
