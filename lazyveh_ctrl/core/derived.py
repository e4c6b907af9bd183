# GENERATED FILE: DO NOT EDIT. Written by `python -m lazyveh_ctrl.symbolic generate`
# from the sympy derivation lazyveh_ctrl.symbolic.derive() with sympy 1.14.0.
# Change the derivation, then run the command again; tests/test_symbolic.py
# checks that this file matches the derivation.
r"""The linear bicycle model as plain numpy code, generated from the sympy derivation.

Each function evaluates one derived quantity of :func:`lazyveh_ctrl.symbolic.derive`
with its common subexpressions eliminated. The arguments are the vehicle
parameters in the order of :data:`lazyveh_ctrl.core.conventions.PARAM_NAMES` (SI
units), then the operating point where the quantity depends on it; all
broadcast against each other as numpy arrays. Nothing here is checked: the
callers validate their inputs.

This module imports numpy only, so a numeric path never pays for sympy.
"""

import numpy

__all__ = ['characteristic_speed', 'critical_speed', 'force_coefficients', 'force_system', 'lag_times', 'stability_denominator', 'stability_factor', 'state_space', 'steady_state', 'steady_state_derivative', 'tangent_speed', 'tire_forces', 'ARGUMENTS', 'SOURCE', 'SYMPY_VERSION']

#: sympy version that wrote this file.
SYMPY_VERSION = '1.14.0'


def _vector(*entries):
    """Entries broadcast against each other, stacked on a new last axis."""
    arrays = numpy.broadcast_arrays(*(numpy.asarray(e, dtype=float) for e in entries))
    return numpy.stack(arrays, axis=-1)


def _matrix(rows, cols, *entries):
    """Entries in row-major order as an array of shape (..., rows, cols)."""
    flat = _vector(*entries)
    return flat.reshape(flat.shape[:-1] + (rows, cols))


def tire_forces(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear, v_x, v_y, r, delta):
    r"""Lateral tire forces of the linear tire law.

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].
    v_x : array_like
        Forward speed [m/s], > 0.
    v_y : array_like
        Lateral velocity of the mass centre [m/s].
    r : array_like
        Yaw rate [rad/s].
    delta : array_like
        Steer angle of the front wheel [rad].

    Returns
    -------
    ndarray, shape (..., 2)
        ``F_y1, F_y2`` [N], front and rear axle.

    Notes
    -----
    Eqs. (1.2)-(1.3), (1.6): :math:`F_{yi} = -C_{\alpha i}\alpha_i`.
    """
    _x0 = v_x**(-1.0)
    return _vector(
        -cornering_stiffness_front*(_x0*(a1*r + v_y) - delta),
        -_x0*cornering_stiffness_rear*(-a2*r + v_y),
    )


def force_system(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear, v_x, v_y, r, delta):
    r"""Force system at the mass centre.

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].
    v_x : array_like
        Forward speed [m/s], > 0.
    v_y : array_like
        Lateral velocity of the mass centre [m/s].
    r : array_like
        Yaw rate [rad/s].
    delta : array_like
        Steer angle of the front wheel [rad].

    Returns
    -------
    ndarray, shape (..., 2)
        ``F_y`` [N], ``M_z`` [N m].

    Notes
    -----
    Eqs. (1.4)-(1.5).
    """
    _x0 = v_x**(-1.0)
    _x1 = _x0*v_y
    _x2 = _x1*cornering_stiffness_front
    _x3 = _x0*r
    _x4 = _x3*cornering_stiffness_front
    return _vector(
        _x0*a2*cornering_stiffness_rear*r - _x1*cornering_stiffness_rear - _x2 - _x4*a1 + cornering_stiffness_front*delta,
        _x0*a2*cornering_stiffness_rear*v_y - _x2*a1 - _x3*a2**2*cornering_stiffness_rear - _x4*a1**2 + a1*cornering_stiffness_front*delta,
    )


def force_coefficients(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear, v_x):
    r"""Force-system coefficients.

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].
    v_x : array_like
        Forward speed [m/s], > 0.

    Returns
    -------
    ndarray, shape (..., 6)
        ``C_r, C_beta, C_delta, D_r, D_beta, D_delta`` [N s/rad, N/rad, N/rad,
        N m s/rad, N m/rad, N m/rad].

    Notes
    -----
    Eqs. (1.7)-(1.8).
    """
    _x0 = v_x**(-1.0)
    _x1 = a1*cornering_stiffness_front
    return _vector(
        -_x0*_x1 + _x0*a2*cornering_stiffness_rear,
        -cornering_stiffness_front - cornering_stiffness_rear,
        cornering_stiffness_front,
        -_x0*a1**2*cornering_stiffness_front - _x0*a2**2*cornering_stiffness_rear,
        -_x1 + a2*cornering_stiffness_rear,
        _x1,
    )


def state_space(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear, v_x):
    r"""State-space matrices of the lateral plant.

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].
    v_x : array_like
        Forward speed [m/s], > 0.

    Returns
    -------
    A, B, C, D : ndarray
        Shapes (..., 2, 2), (..., 2, 1), (..., 5, 2), (..., 5, 1); states ``v_y, r``,
        input ``delta``, outputs ``v_y, r, beta, a_y, kappa``.

    Notes
    -----
    Eq. (1.14), outputs eqs. (1.19), (1.70), (1.38).
    """
    _x0 = mass**(-1.0)
    _x1 = v_x**(-1.0)
    _x2 = _x0*_x1
    _x3 = a1*cornering_stiffness_front
    _x4 = _x3 - a2*cornering_stiffness_rear
    _x5 = yaw_inertia**(-1.0)
    _x6 = _x1*_x5
    _x7 = _x0*cornering_stiffness_front
    return (
        _matrix(2, 2, _x2*(-cornering_stiffness_front - cornering_stiffness_rear), _x2*(-_x4 - mass*v_x**2), -_x4*_x6, _x6*(-a1**2*cornering_stiffness_front - a2**2*cornering_stiffness_rear)),
        _matrix(2, 1, _x7, _x3*_x5),
        _matrix(5, 2, 1, 0, 0, 1, _x1, 0, _x0*(-_x1*cornering_stiffness_front - _x1*cornering_stiffness_rear), _x0*(-_x1*_x3 + _x1*a2*cornering_stiffness_rear), 0, _x1),
        _matrix(5, 1, 0, 0, 0, _x7, 0),
    )


def steady_state(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear, v_x):
    r"""Steady-state responses G(0) of the five outputs.

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].
    v_x : array_like
        Forward speed [m/s], > 0.

    Returns
    -------
    ndarray, shape (..., 5)
        ``S_y`` [m/s/rad], ``S_r`` [1/s], ``S_beta`` [-], ``S_a`` [m/s^2/rad],
        ``S_kappa`` [1/(m rad)].

    Notes
    -----
    Eqs. (1.21)-(1.24), (1.40).
    """
    _x0 = a2*cornering_stiffness_rear
    _x1 = a2**2*cornering_stiffness_rear
    _x2 = v_x**2
    _x3 = cornering_stiffness_front*cornering_stiffness_rear
    _x4 = (-_x0*_x2*mass - _x1*cornering_stiffness_front + _x2*a1*cornering_stiffness_front*mass - _x3*a1**2 - 2*_x3*a1*a2)**(-1.0)
    _x5 = _x4*cornering_stiffness_front*(-_x0*a1 - _x1 + _x2*a1*mass)
    _x6 = _x3*_x4*(a1 + a2)
    return _vector(
        _x5*v_x,
        -_x6*v_x,
        _x5,
        -_x2*_x6,
        -_x6,
    )


def steady_state_derivative(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear, v_x):
    r"""Slopes G'(0) of the transfer functions from delta.

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].
    v_x : array_like
        Forward speed [m/s], > 0.

    Returns
    -------
    ndarray, shape (..., 5)
        In the order ``v_y, r, beta, a_y, kappa`` [output unit s/rad].

    Notes
    -----
    The derivative in s at s = 0 of :math:`G(s) = C(sI - A)^{-1}B + D`.
    """
    _x0 = cornering_stiffness_rear**2
    _x1 = _x0*yaw_inertia
    _x2 = _x1*a1
    _x3 = a2**2
    _x4 = _x0*mass
    _x5 = a1**2
    _x6 = a1**3
    _x7 = cornering_stiffness_front*cornering_stiffness_rear
    _x8 = _x7*a2
    _x9 = a2**3
    _x10 = _x4*_x9
    _x11 = v_x**2
    _x12 = _x5*_x7
    _x13 = mass**2
    _x14 = -_x1*_x3 - _x10*a1 + _x11*_x13*_x3*a1*cornering_stiffness_rear + _x11*_x13*_x6*cornering_stiffness_front + _x11*a1*cornering_stiffness_rear*mass*yaw_inertia + _x11*a2*cornering_stiffness_rear*mass*yaw_inertia - _x12*_x3*mass - _x2*a2 - _x4*a2**4 + _x5*cornering_stiffness_front*cornering_stiffness_rear*yaw_inertia - _x6*_x8*mass + a1*a2*cornering_stiffness_front*cornering_stiffness_rear*yaw_inertia
    _x15 = _x3*_x7
    _x16 = 2*a1
    _x17 = _x11*mass
    _x18 = a2*cornering_stiffness_rear
    _x19 = (_x11*a1*cornering_stiffness_front*mass - _x12 - _x15 - _x16*_x8 - _x17*_x18)**(-2.0)
    _x20 = _x11*cornering_stiffness_front
    _x21 = _x19*_x20
    _x22 = _x7*yaw_inertia
    _x23 = _x12*a2
    _x24 = _x1*a2 + _x10 - _x11*_x13*_x18*a1 + _x13*_x20*_x5 - _x15*a1*mass + _x2 + _x22*a1 + _x22*a2 - _x23*mass + _x3*_x4*a1
    _x25 = _x19*v_x
    _x26 = _x25*cornering_stiffness_front
    _x27 = _x11*yaw_inertia
    _x28 = _x17*cornering_stiffness_front
    return _vector(
        _x14*_x21,
        -_x21*_x24,
        _x14*_x26,
        -_x25*_x7*(a1 + a2)*(-_x15*_x16 - _x23 + _x27*cornering_stiffness_front + _x27*cornering_stiffness_rear + _x28*_x5 + _x28*a1*a2 - _x7*_x9),
        -_x24*_x26,
    )


def lag_times(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear, v_x):
    r"""Lag times tau = -G'(0)/G(0).

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].
    v_x : array_like
        Forward speed [m/s], > 0.

    Returns
    -------
    ndarray, shape (..., 5)
        In the order ``v_y, r, beta, a_y, kappa`` [s]; infinite or nan where G(0) = 0.

    Notes
    -----
    The first-order lag of each output under a slow steer ramp.
    """
    _x0 = a2*cornering_stiffness_rear
    _x1 = _x0*a1
    _x2 = a2**2
    _x3 = _x2*cornering_stiffness_rear
    _x4 = v_x**2
    _x5 = cornering_stiffness_rear**2
    _x6 = _x5*yaw_inertia
    _x7 = _x6*a1
    _x8 = _x5*mass
    _x9 = a1**2
    _x10 = a1**3
    _x11 = a2**3
    _x12 = _x11*_x8
    _x13 = _x3*cornering_stiffness_front
    _x14 = _x13*mass
    _x15 = mass**2
    _x16 = cornering_stiffness_front*cornering_stiffness_rear
    _x17 = _x4*mass
    _x18 = (-_x0*_x17 - 2*_x1*cornering_stiffness_front - _x13 - _x16*_x9 + _x4*a1*cornering_stiffness_front*mass)**(-1.0)
    _x19 = _x18*v_x
    _x20 = -_x19*(-_x0*_x10*cornering_stiffness_front*mass + _x10*_x15*_x4*cornering_stiffness_front - _x12*a1 - _x14*_x9 + _x15*_x2*_x4*a1*cornering_stiffness_rear - _x2*_x6 + _x4*a1*cornering_stiffness_rear*mass*yaw_inertia + _x4*a2*cornering_stiffness_rear*mass*yaw_inertia - _x7*a2 - _x8*a2**4 + _x9*cornering_stiffness_front*cornering_stiffness_rear*yaw_inertia + a1*a2*cornering_stiffness_front*cornering_stiffness_rear*yaw_inertia)/(-_x1 - _x3 + _x4*a1*mass)
    _x21 = _x0*cornering_stiffness_front
    _x22 = _x21*_x9
    _x23 = _x15*_x4
    _x24 = _x9*cornering_stiffness_front
    _x25 = -_x19*(-_x1*_x23 + _x12 - _x14*a1 + _x16*a1*yaw_inertia + _x2*_x8*a1 + _x21*yaw_inertia - _x22*mass + _x23*_x24 + _x6*a2 + _x7)/(cornering_stiffness_rear*(a1 + a2))
    _x26 = _x4*yaw_inertia
    return _vector(
        _x20,
        _x25,
        _x20,
        -_x18*(-_x11*_x16 - 2*_x13*a1 + _x17*_x24 + _x17*a1*a2*cornering_stiffness_front - _x22 + _x26*cornering_stiffness_front + _x26*cornering_stiffness_rear)/v_x,
        _x25,
    )


def stability_denominator(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear, v_x):
    r"""Denominator D of the steady-state responses.

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].
    v_x : array_like
        Forward speed [m/s], > 0.

    Returns
    -------
    ndarray
        D [N^2/rad^2 m^2]; it vanishes at the critical speed.

    Notes
    -----
    Eq. (1.28).
    """
    _x0 = cornering_stiffness_front*cornering_stiffness_rear
    _x1 = mass*v_x**2
    return numpy.asarray(_x0*a1**2 + 2*_x0*a1*a2 + _x0*a2**2 - _x1*a1*cornering_stiffness_front + _x1*a2*cornering_stiffness_rear, dtype=float)


def stability_factor(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear):
    r"""Stability factor K.

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].

    Returns
    -------
    ndarray
        K [s^2/m^2].

    Notes
    -----
    Eq. (1.31).
    """
    return numpy.asarray(-mass*(a1*cornering_stiffness_front - a2*cornering_stiffness_rear)/(cornering_stiffness_front*cornering_stiffness_rear*(a1 + a2)**2), dtype=float)


def critical_speed(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear):
    r"""Critical speed sqrt(-1/K) of an oversteer vehicle.

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].

    Returns
    -------
    ndarray
        [m/s]; nan where K >= 0 (no critical speed).

    Notes
    -----
    Eq. (1.30).
    """
    return numpy.asarray(numpy.sqrt(cornering_stiffness_front)*numpy.sqrt(cornering_stiffness_rear)*(a1 + a2)*numpy.sqrt((a1*cornering_stiffness_front - a2*cornering_stiffness_rear)**(-1.0))/numpy.sqrt(mass), dtype=float)


def characteristic_speed(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear):
    r"""Characteristic speed sqrt(1/K) of an understeer vehicle.

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].

    Returns
    -------
    ndarray
        [m/s]; nan where K <= 0.

    Notes
    -----
    Sect. 1.1, with eq. (1.31).
    """
    return numpy.asarray(numpy.sqrt(cornering_stiffness_front)*numpy.sqrt(cornering_stiffness_rear)*numpy.sqrt(-1/(a1*cornering_stiffness_front - a2*cornering_stiffness_rear))*(a1 + a2)/numpy.sqrt(mass), dtype=float)


def tangent_speed(mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear):
    r"""Tangent speed, where S_beta = 0.

    Parameters
    ----------
    mass, a1, a2, yaw_inertia, cornering_stiffness_front, cornering_stiffness_rear : array_like
        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].

    Returns
    -------
    ndarray
        [m/s].

    Notes
    -----
    The positive root in v_x of the numerator of S_beta, eq. (1.23).
    """
    return numpy.asarray(numpy.sqrt(a2)*numpy.sqrt(cornering_stiffness_rear)*numpy.sqrt(a1 + a2)/(numpy.sqrt(a1)*numpy.sqrt(mass)), dtype=float)


#: Arguments of each function, in order.
ARGUMENTS = {
    'tire_forces': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear', 'v_x', 'v_y', 'r', 'delta'),
    'force_system': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear', 'v_x', 'v_y', 'r', 'delta'),
    'force_coefficients': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear', 'v_x'),
    'state_space': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear', 'v_x'),
    'steady_state': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear', 'v_x'),
    'steady_state_derivative': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear', 'v_x'),
    'lag_times': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear', 'v_x'),
    'stability_denominator': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear', 'v_x'),
    'stability_factor': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear'),
    'critical_speed': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear'),
    'characteristic_speed': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear'),
    'tangent_speed': ('mass', 'a1', 'a2', 'yaw_inertia', 'cornering_stiffness_front', 'cornering_stiffness_rear'),
}

#: sympy ``srepr`` of each function's source expressions (row-major for matrices).
SOURCE = {
    'tire_forces': (
        "Mul(Integer(-1), Symbol('C_alpha1', positive=True), Add(Mul(Integer(-1), Symbol('delta', real=True)), Mul(Pow(Symbol('v_x', positive=True), Integer(-1)), Add(Mul(Symbol('a_1', positive=True), Symbol('r', real=True)), Symbol('v_y', real=True)))))",
        "Mul(Integer(-1), Symbol('C_alpha2', positive=True), Pow(Symbol('v_x', positive=True), Integer(-1)), Add(Mul(Integer(-1), Symbol('a_2', positive=True), Symbol('r', real=True)), Symbol('v_y', real=True)))",
    ),
    'force_system': (
        "Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('r', real=True), Pow(Symbol('v_x', positive=True), Integer(-1))), Mul(Symbol('C_alpha1', positive=True), Symbol('delta', real=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Pow(Symbol('v_x', positive=True), Integer(-1)), Symbol('v_y', real=True)), Mul(Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('r', real=True), Pow(Symbol('v_x', positive=True), Integer(-1))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Pow(Symbol('v_x', positive=True), Integer(-1)), Symbol('v_y', real=True)))",
        "Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Symbol('r', real=True), Pow(Symbol('v_x', positive=True), Integer(-1))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('delta', real=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Pow(Symbol('v_x', positive=True), Integer(-1)), Symbol('v_y', real=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('r', real=True), Pow(Symbol('v_x', positive=True), Integer(-1))), Mul(Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Pow(Symbol('v_x', positive=True), Integer(-1)), Symbol('v_y', real=True)))",
    ),
    'force_coefficients': (
        "Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Pow(Symbol('v_x', positive=True), Integer(-1))), Mul(Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Pow(Symbol('v_x', positive=True), Integer(-1))))",
        "Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True)))",
        "Symbol('C_alpha1', positive=True)",
        "Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(-1))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(-1))))",
        "Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True)), Mul(Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True)))",
        "Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True))",
    ),
    'state_space': (
        "Mul(Pow(Symbol('m', positive=True), Integer(-1)), Pow(Symbol('v_x', positive=True), Integer(-1)), Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True))))",
        "Mul(Pow(Symbol('m', positive=True), Integer(-1)), Pow(Symbol('v_x', positive=True), Integer(-1)), Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True)), Mul(Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))))",
        "Mul(Pow(Symbol('I_z', positive=True), Integer(-1)), Pow(Symbol('v_x', positive=True), Integer(-1)), Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True)), Mul(Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True))))",
        "Mul(Pow(Symbol('I_z', positive=True), Integer(-1)), Pow(Symbol('v_x', positive=True), Integer(-1)), Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)))))",
        "Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('m', positive=True), Integer(-1)))",
        "Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('I_z', positive=True), Integer(-1)), Symbol('a_1', positive=True))",
        'Integer(1)',
        'Integer(0)',
        'Integer(0)',
        'Integer(1)',
        "Pow(Symbol('v_x', positive=True), Integer(-1))",
        'Integer(0)',
        "Mul(Pow(Symbol('m', positive=True), Integer(-1)), Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Pow(Symbol('v_x', positive=True), Integer(-1))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Pow(Symbol('v_x', positive=True), Integer(-1)))))",
        "Mul(Pow(Symbol('m', positive=True), Integer(-1)), Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Pow(Symbol('v_x', positive=True), Integer(-1))), Mul(Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Pow(Symbol('v_x', positive=True), Integer(-1)))))",
        'Integer(0)',
        "Pow(Symbol('v_x', positive=True), Integer(-1))",
        'Integer(0)',
        'Integer(0)',
        'Integer(0)',
        "Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('m', positive=True), Integer(-1)))",
        'Integer(0)',
    ),
    'steady_state': (
        "Mul(Symbol('C_alpha1', positive=True), Symbol('v_x', positive=True), Add(Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)))",
        "Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('v_x', positive=True), Add(Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)))",
        "Mul(Symbol('C_alpha1', positive=True), Add(Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)))",
        "Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)), Add(Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)))",
        "Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Add(Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)))",
    ),
    'steady_state_derivative': (
        "Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-2)), Add(Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(3)), Symbol('a_2', positive=True), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(3)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(3)), Symbol('m', positive=True)), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(4)), Symbol('m', positive=True)), Mul(Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2)))))",
        "Mul(Integer(-1), Symbol('C_alpha1', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-2)), Add(Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True)), Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Symbol('a_2', positive=True), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_1', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_2', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(3)), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2)))))",
        "Mul(Symbol('C_alpha1', positive=True), Symbol('v_x', positive=True), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-2)), Add(Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(3)), Symbol('a_2', positive=True), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(3)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(3)), Symbol('m', positive=True)), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(4)), Symbol('m', positive=True)), Mul(Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2)))))",
        "Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('v_x', positive=True), Add(Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-2)), Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Symbol('a_2', positive=True)), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(3))), Mul(Symbol('C_alpha1', positive=True), Symbol('I_z', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))))",
        "Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('v_x', positive=True), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-2)), Add(Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True)), Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Symbol('a_2', positive=True), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_1', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_2', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(3)), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2)))))",
    ),
    'lag_times': (
        "Mul(Integer(-1), Symbol('v_x', positive=True), Pow(Add(Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)), Add(Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(3)), Symbol('a_2', positive=True), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(3)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(3)), Symbol('m', positive=True)), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(4)), Symbol('m', positive=True)), Mul(Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2)))))",
        "Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(-1)), Symbol('v_x', positive=True), Pow(Add(Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Integer(-1)), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)), Add(Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True)), Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Symbol('a_2', positive=True), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_1', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_2', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(3)), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2)))))",
        "Mul(Integer(-1), Symbol('v_x', positive=True), Pow(Add(Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)), Add(Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(3)), Symbol('a_2', positive=True), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(3)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(3)), Symbol('m', positive=True)), Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(4)), Symbol('m', positive=True)), Mul(Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2)))))",
        "Mul(Integer(-1), Pow(Symbol('v_x', positive=True), Integer(-1)), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)), Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Symbol('a_2', positive=True)), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(3))), Mul(Symbol('C_alpha1', positive=True), Symbol('I_z', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))))",
        "Mul(Integer(-1), Pow(Symbol('C_alpha2', positive=True), Integer(-1)), Symbol('v_x', positive=True), Pow(Add(Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Integer(-1)), Pow(Add(Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(-1), Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2)))), Integer(-1)), Add(Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_1', positive=True)), Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('I_z', positive=True), Symbol('a_2', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Symbol('a_2', positive=True), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Symbol('C_alpha1', positive=True), Pow(Symbol('a_1', positive=True), Integer(2)), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_1', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('I_z', positive=True), Symbol('a_2', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Symbol('a_1', positive=True), Pow(Symbol('a_2', positive=True), Integer(2)), Symbol('m', positive=True)), Mul(Pow(Symbol('C_alpha2', positive=True), Integer(2)), Pow(Symbol('a_2', positive=True), Integer(3)), Symbol('m', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True), Pow(Symbol('m', positive=True), Integer(2)), Pow(Symbol('v_x', positive=True), Integer(2)))))",
    ),
    'stability_denominator': (
        "Add(Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_1', positive=True), Integer(2))), Mul(Integer(2), Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Mul(Symbol('C_alpha1', positive=True), Symbol('C_alpha2', positive=True), Pow(Symbol('a_2', positive=True), Integer(2))), Mul(Integer(-1), Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))), Mul(Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True), Symbol('m', positive=True), Pow(Symbol('v_x', positive=True), Integer(2))))",
    ),
    'stability_factor': (
        "Mul(Integer(-1), Pow(Symbol('C_alpha1', positive=True), Integer(-1)), Pow(Symbol('C_alpha2', positive=True), Integer(-1)), Symbol('m', positive=True), Pow(Add(Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Integer(-2)), Add(Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True))))",
    ),
    'critical_speed': (
        "Mul(Pow(Symbol('C_alpha1', positive=True), Rational(1, 2)), Pow(Symbol('C_alpha2', positive=True), Rational(1, 2)), Pow(Symbol('m', positive=True), Rational(-1, 2)), Add(Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Pow(Pow(Add(Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True))), Integer(-1)), Rational(1, 2)))",
    ),
    'characteristic_speed': (
        "Mul(Pow(Symbol('C_alpha1', positive=True), Rational(1, 2)), Pow(Symbol('C_alpha2', positive=True), Rational(1, 2)), Pow(Symbol('m', positive=True), Rational(-1, 2)), Pow(Mul(Integer(-1), Pow(Add(Mul(Symbol('C_alpha1', positive=True), Symbol('a_1', positive=True)), Mul(Integer(-1), Symbol('C_alpha2', positive=True), Symbol('a_2', positive=True))), Integer(-1))), Rational(1, 2)), Add(Symbol('a_1', positive=True), Symbol('a_2', positive=True)))",
    ),
    'tangent_speed': (
        "Mul(Pow(Symbol('C_alpha2', positive=True), Rational(1, 2)), Pow(Symbol('a_1', positive=True), Rational(-1, 2)), Pow(Symbol('a_2', positive=True), Rational(1, 2)), Pow(Symbol('m', positive=True), Rational(-1, 2)), Pow(Add(Symbol('a_1', positive=True), Symbol('a_2', positive=True)), Rational(1, 2)))",
    ),
}
