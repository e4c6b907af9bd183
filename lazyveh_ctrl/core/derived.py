# GENERATED FILE: DO NOT EDIT. Written by `python -m lazyveh_ctrl.symbolic generate`
# from the sympy derivations lazyveh_ctrl.symbolic.derive() and derive_tires()
# with sympy 1.14.0.
# Change the derivation, then run the command again; tests/test_symbolic.py
# checks that this file matches the derivation.
r"""The bicycle model and its tire laws as plain numpy code, generated from sympy.

Each function evaluates one derived quantity of :func:`lazyveh_ctrl.symbolic.derive`
or :func:`lazyveh_ctrl.symbolic.derive_tires` with its common subexpressions
eliminated. The bicycle model's arguments are the vehicle parameters in the
order of :data:`lazyveh_ctrl.core.conventions.PARAM_NAMES` (SI units), then the
operating point where the quantity depends on it; a tire law (``tire_force_*``,
``tire_slope_*``, ``fiala_sliding_angle``) takes one axle's slip angle, load,
friction, cornering stiffness and shape factors. All broadcast against each
other as numpy arrays. Nothing here is checked: the callers validate their
inputs.

This module imports numpy only, so a numeric path never pays for sympy.
"""

import numpy

__all__ = ['characteristic_speed', 'critical_speed', 'fiala_sliding_angle', 'force_coefficients', 'force_system', 'lag_times', 'stability_denominator', 'stability_factor', 'state_space', 'steady_state', 'steady_state_derivative', 'tangent_speed', 'tire_force_fiala', 'tire_force_linear', 'tire_force_pacejka', 'tire_forces', 'tire_slope_fiala', 'tire_slope_linear', 'tire_slope_pacejka', 'ARGUMENTS', 'SOURCE', 'SYMPY_VERSION']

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


def tire_force_linear(alpha, cornering_stiffness):
    r"""Lateral force of one axle, the linear tire law.

    Parameters
    ----------
    alpha : array_like
        Tire side-slip angle of the axle [rad], eq. (1.2).
    cornering_stiffness : array_like
        Cornering stiffness of the axle at the load F_z [N/rad], > 0.

    Returns
    -------
    ndarray
        F_y [N]; its slope at alpha = 0 is -cornering_stiffness.

    Notes
    -----
    Eq. (1.3): :math:`F_y = -C_\alpha\alpha`.
    """
    return numpy.asarray(-alpha*cornering_stiffness, dtype=float)


def tire_slope_linear(cornering_stiffness):
    r"""Slope dF_y/dalpha of one axle, the linear tire law.

    Parameters
    ----------
    cornering_stiffness : array_like
        Cornering stiffness of the axle at the load F_z [N/rad], > 0.

    Returns
    -------
    ndarray
        [N/rad]; -cornering_stiffness at alpha = 0.

    Notes
    -----
    Eq. (1.3): :math:`F_y = -C_\alpha\alpha`.
    """
    return numpy.asarray(-cornering_stiffness, dtype=float)


def tire_force_fiala(alpha, F_z, mu, cornering_stiffness):
    r"""Lateral force of one axle, the Fiala tire (brush model).

    Parameters
    ----------
    alpha : array_like
        Tire side-slip angle of the axle [rad], eq. (1.2).
    F_z : array_like
        Normal load of the axle [N], > 0.
    mu : array_like
        Friction coefficient [-], > 0.
    cornering_stiffness : array_like
        Cornering stiffness of the axle at the load F_z [N/rad], > 0.

    Returns
    -------
    ndarray
        F_y [N]; its slope at alpha = 0 is -cornering_stiffness.

    Notes
    -----
    The brush model (:func:`lazyveh_ctrl.symbolic.derive_tires`): a cubic in :math:`\tan\alpha`
    below :math:`\alpha_{sl} = \arctan(3\mu F_z/C_\alpha)`, :math:`-\mu F_z\,\mathrm{sign}\,\alpha` beyond.
    """
    _x0 = numpy.tan(alpha)
    _x1 = F_z*mu
    return numpy.asarray(numpy.where(numpy.less(abs(alpha), numpy.arctan(3*_x1/cornering_stiffness)), -_x0*cornering_stiffness + (1/3)*_x0*cornering_stiffness**2*abs(_x0)/(F_z*mu) - 1/27*_x0**3*cornering_stiffness**3/(F_z**2*mu**2), -_x1*numpy.sign(alpha)), dtype=float)


def tire_slope_fiala(alpha, F_z, mu, cornering_stiffness):
    r"""Slope dF_y/dalpha of one axle, the Fiala tire (brush model).

    Parameters
    ----------
    alpha : array_like
        Tire side-slip angle of the axle [rad], eq. (1.2).
    F_z : array_like
        Normal load of the axle [N], > 0.
    mu : array_like
        Friction coefficient [-], > 0.
    cornering_stiffness : array_like
        Cornering stiffness of the axle at the load F_z [N/rad], > 0.

    Returns
    -------
    ndarray
        [N/rad]; -cornering_stiffness at alpha = 0.

    Notes
    -----
    The brush model (:func:`lazyveh_ctrl.symbolic.derive_tires`): a cubic in :math:`\tan\alpha`
    below :math:`\alpha_{sl} = \arctan(3\mu F_z/C_\alpha)`, :math:`-\mu F_z\,\mathrm{sign}\,\alpha` beyond.
    """
    _x0 = numpy.tan(alpha)
    _x1 = _x0**2
    _x2 = _x1 + 1
    _x3 = F_z**(-1.0)
    _x4 = cornering_stiffness**2
    _x5 = mu**(-1.0)
    return numpy.asarray(numpy.where(numpy.less(abs(alpha), numpy.arctan(3*F_z*mu/cornering_stiffness)), (1/3)*_x0*_x2*_x3*_x4*_x5*numpy.sign(_x0) + (1/3)*_x2*_x3*_x4*_x5*abs(_x0) - _x2*cornering_stiffness - 1/27*_x1*cornering_stiffness**3*(3*_x1 + 3)/(F_z**2*mu**2), 0), dtype=float)


def tire_force_pacejka(alpha, F_z, mu, cornering_stiffness, pacejka_C, pacejka_E):
    r"""Lateral force of one axle, the Pacejka tire (Magic Formula).

    Parameters
    ----------
    alpha : array_like
        Tire side-slip angle of the axle [rad], eq. (1.2).
    F_z : array_like
        Normal load of the axle [N], > 0.
    mu : array_like
        Friction coefficient [-], > 0.
    cornering_stiffness : array_like
        Cornering stiffness of the axle at the load F_z [N/rad], > 0.
    pacejka_C : array_like
        Magic Formula shape factor C [-].
    pacejka_E : array_like
        Magic Formula curvature factor E [-].

    Returns
    -------
    ndarray
        F_y [N]; its slope at alpha = 0 is -cornering_stiffness.

    Notes
    -----
    The Magic Formula with :math:`D = \mu F_z` and :math:`B = C_\alpha/(C D)`.
    """
    _x0 = alpha*cornering_stiffness/(F_z*mu*pacejka_C)
    _x1 = -_x0
    return numpy.asarray(F_z*mu*numpy.sin(pacejka_C*numpy.arctan(_x1 + pacejka_E*(-_x1 - numpy.arctan(_x0)))), dtype=float)


def tire_slope_pacejka(alpha, F_z, mu, cornering_stiffness, pacejka_C, pacejka_E):
    r"""Slope dF_y/dalpha of one axle, the Pacejka tire (Magic Formula).

    Parameters
    ----------
    alpha : array_like
        Tire side-slip angle of the axle [rad], eq. (1.2).
    F_z : array_like
        Normal load of the axle [N], > 0.
    mu : array_like
        Friction coefficient [-], > 0.
    cornering_stiffness : array_like
        Cornering stiffness of the axle at the load F_z [N/rad], > 0.
    pacejka_C : array_like
        Magic Formula shape factor C [-].
    pacejka_E : array_like
        Magic Formula curvature factor E [-].

    Returns
    -------
    ndarray
        [N/rad]; -cornering_stiffness at alpha = 0.

    Notes
    -----
    The Magic Formula with :math:`D = \mu F_z` and :math:`B = C_\alpha/(C D)`.
    """
    _x0 = cornering_stiffness/(F_z*mu*pacejka_C)
    _x1 = _x0*alpha
    _x2 = -_x1
    _x3 = _x2 + pacejka_E*(-_x2 - numpy.arctan(_x1))
    return numpy.asarray(F_z*mu*pacejka_C*(-_x0 + pacejka_E*(_x0 - _x0/(1 + alpha**2*cornering_stiffness**2/(F_z**2*mu**2*pacejka_C**2))))*numpy.cos(pacejka_C*numpy.arctan(_x3))/(_x3**2 + 1), dtype=float)


def fiala_sliding_angle(F_z, mu, cornering_stiffness):
    r"""Slip angle where the whole contact patch of a Fiala tire slides.

    Parameters
    ----------
    F_z : array_like
        Normal load of the axle [N], > 0.
    mu : array_like
        Friction coefficient [-], > 0.
    cornering_stiffness : array_like
        Cornering stiffness of the axle at the load F_z [N/rad], > 0.

    Returns
    -------
    ndarray
        alpha_sl [rad].

    Notes
    -----
    :math:`\alpha_{sl} = \arctan(3\mu F_z/C_\alpha)`.
    """
    return numpy.asarray(numpy.arctan(3*F_z*mu/cornering_stiffness), dtype=float)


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
    'tire_force_linear': ('alpha', 'cornering_stiffness'),
    'tire_slope_linear': ('cornering_stiffness',),
    'tire_force_fiala': ('alpha', 'F_z', 'mu', 'cornering_stiffness'),
    'tire_slope_fiala': ('alpha', 'F_z', 'mu', 'cornering_stiffness'),
    'tire_force_pacejka': ('alpha', 'F_z', 'mu', 'cornering_stiffness', 'pacejka_C', 'pacejka_E'),
    'tire_slope_pacejka': ('alpha', 'F_z', 'mu', 'cornering_stiffness', 'pacejka_C', 'pacejka_E'),
    'fiala_sliding_angle': ('F_z', 'mu', 'cornering_stiffness'),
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
    'tire_force_linear': (
        "Mul(Integer(-1), Symbol('C_alpha', positive=True), Symbol('alpha', real=True))",
    ),
    'tire_slope_linear': (
        "Mul(Integer(-1), Symbol('C_alpha', positive=True))",
    ),
    'tire_force_fiala': (
        "Piecewise(ExprCondPair(Add(Mul(Integer(-1), Rational(1, 27), Pow(Symbol('C_alpha', positive=True), Integer(3)), Pow(Symbol('F_z', positive=True), Integer(-2)), Pow(Symbol('mu', positive=True), Integer(-2)), Pow(tan(Symbol('alpha', real=True)), Integer(3))), Mul(Rational(1, 3), Pow(Symbol('C_alpha', positive=True), Integer(2)), Pow(Symbol('F_z', positive=True), Integer(-1)), Pow(Symbol('mu', positive=True), Integer(-1)), tan(Symbol('alpha', real=True)), Abs(tan(Symbol('alpha', real=True)))), Mul(Integer(-1), Symbol('C_alpha', positive=True), tan(Symbol('alpha', real=True)))), StrictLessThan(Abs(Symbol('alpha', real=True)), atan(Mul(Integer(3), Pow(Symbol('C_alpha', positive=True), Integer(-1)), Symbol('F_z', positive=True), Symbol('mu', positive=True))))), ExprCondPair(Mul(Integer(-1), Symbol('F_z', positive=True), Symbol('mu', positive=True), sign(Symbol('alpha', real=True))), true))",
    ),
    'tire_slope_fiala': (
        "Piecewise(ExprCondPair(Add(Mul(Integer(-1), Rational(1, 27), Pow(Symbol('C_alpha', positive=True), Integer(3)), Pow(Symbol('F_z', positive=True), Integer(-2)), Pow(Symbol('mu', positive=True), Integer(-2)), Add(Mul(Integer(3), Pow(tan(Symbol('alpha', real=True)), Integer(2))), Integer(3)), Pow(tan(Symbol('alpha', real=True)), Integer(2))), Mul(Rational(1, 3), Pow(Symbol('C_alpha', positive=True), Integer(2)), Pow(Symbol('F_z', positive=True), Integer(-1)), Pow(Symbol('mu', positive=True), Integer(-1)), Add(Pow(tan(Symbol('alpha', real=True)), Integer(2)), Integer(1)), tan(Symbol('alpha', real=True)), sign(tan(Symbol('alpha', real=True)))), Mul(Rational(1, 3), Pow(Symbol('C_alpha', positive=True), Integer(2)), Pow(Symbol('F_z', positive=True), Integer(-1)), Pow(Symbol('mu', positive=True), Integer(-1)), Add(Pow(tan(Symbol('alpha', real=True)), Integer(2)), Integer(1)), Abs(tan(Symbol('alpha', real=True)))), Mul(Integer(-1), Symbol('C_alpha', positive=True), Add(Pow(tan(Symbol('alpha', real=True)), Integer(2)), Integer(1)))), StrictLessThan(Abs(Symbol('alpha', real=True)), atan(Mul(Integer(3), Pow(Symbol('C_alpha', positive=True), Integer(-1)), Symbol('F_z', positive=True), Symbol('mu', positive=True))))), ExprCondPair(Integer(0), true))",
    ),
    'tire_force_pacejka': (
        "Mul(Symbol('F_z', positive=True), Symbol('mu', positive=True), sin(Mul(Symbol('C', positive=True), atan(Add(Mul(Symbol('E', real=True), Add(Mul(Integer(-1), atan(Mul(Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Symbol('alpha', real=True), Pow(Symbol('mu', positive=True), Integer(-1))))), Mul(Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Symbol('alpha', real=True), Pow(Symbol('mu', positive=True), Integer(-1))))), Mul(Integer(-1), Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Symbol('alpha', real=True), Pow(Symbol('mu', positive=True), Integer(-1))))))))",
    ),
    'tire_slope_pacejka': (
        "Mul(Symbol('C', positive=True), Symbol('F_z', positive=True), Symbol('mu', positive=True), Add(Mul(Symbol('E', real=True), Add(Mul(Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Pow(Symbol('mu', positive=True), Integer(-1))), Mul(Integer(-1), Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Pow(Symbol('mu', positive=True), Integer(-1)), Pow(Add(Integer(1), Mul(Pow(Symbol('C', positive=True), Integer(-2)), Pow(Symbol('C_alpha', positive=True), Integer(2)), Pow(Symbol('F_z', positive=True), Integer(-2)), Pow(Symbol('alpha', real=True), Integer(2)), Pow(Symbol('mu', positive=True), Integer(-2)))), Integer(-1))))), Mul(Integer(-1), Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Pow(Symbol('mu', positive=True), Integer(-1)))), Pow(Add(Pow(Add(Mul(Symbol('E', real=True), Add(Mul(Integer(-1), atan(Mul(Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Symbol('alpha', real=True), Pow(Symbol('mu', positive=True), Integer(-1))))), Mul(Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Symbol('alpha', real=True), Pow(Symbol('mu', positive=True), Integer(-1))))), Mul(Integer(-1), Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Symbol('alpha', real=True), Pow(Symbol('mu', positive=True), Integer(-1)))), Integer(2)), Integer(1)), Integer(-1)), cos(Mul(Symbol('C', positive=True), atan(Add(Mul(Symbol('E', real=True), Add(Mul(Integer(-1), atan(Mul(Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Symbol('alpha', real=True), Pow(Symbol('mu', positive=True), Integer(-1))))), Mul(Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Symbol('alpha', real=True), Pow(Symbol('mu', positive=True), Integer(-1))))), Mul(Integer(-1), Pow(Symbol('C', positive=True), Integer(-1)), Symbol('C_alpha', positive=True), Pow(Symbol('F_z', positive=True), Integer(-1)), Symbol('alpha', real=True), Pow(Symbol('mu', positive=True), Integer(-1))))))))",
    ),
    'fiala_sliding_angle': (
        "atan(Mul(Integer(3), Pow(Symbol('C_alpha', positive=True), Integer(-1)), Symbol('F_z', positive=True), Symbol('mu', positive=True)))",
    ),
}
