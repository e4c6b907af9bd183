"""Names, units and number conventions of the model: the one home of each.

Every layer imports these; nothing else defines them. Signals are addressed by
these names outside the core (``'v_y'``, ``'r'``, ``'a_y'``), and every unit
is SI.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "COEFFICIENT_NAMES",
    "CRITICAL_FRACTION",
    "DELTA_MAX",
    "DELTA_RATE_MAX",
    "DT",
    "ENGINES",
    "FEEDBACKS",
    "ICR_V_X_RANGE",
    "LIMIT_RANGES",
    "LIMIT_RTOL",
    "LONGITUDINAL_LIMITS",
    "LAWS",
    "OUTPUTS",
    "OUTPUT_UNITS",
    "PARAMETER_UNITS",
    "PARAM_NAMES",
    "PATH_OUTPUTS",
    "PATH_STATES",
    "FMVSS126_A_FROM",
    "ISO3888_2_PATHS",
    "PROVING_GROUND_TESTS",
    "SIGNAL_UNITS",
    "STATES",
    "STEADY_STATE_NAMES",
    "STEADY_STATE_UNITS",
    "finite_or_none",
    "no_negative_zero",
]

#: Physical fields of a vehicle, in the order of the last axis of the core's
#: ``params`` arrays, with their SI units.
PARAMETER_UNITS = {
    "mass": "kg",
    "a1": "m",
    "a2": "m",
    "yaw_inertia": "kg m^2",
    "cornering_stiffness_front": "N/rad",
    "cornering_stiffness_rear": "N/rad",
}
#: Order of the vehicle parameters on the last axis of ``params``.
PARAM_NAMES = tuple(PARAMETER_UNITS)

#: States of the lateral plant, eq. (1.14).
STATES = ("v_y", "r")
#: Outputs of the lateral plant, in order (also the order of the S_* gains).
OUTPUTS = ("v_y", "r", "beta", "a_y", "kappa")
#: Units of the outputs.
OUTPUT_UNITS = {"v_y": "m/s", "r": "rad/s", "beta": "rad", "a_y": "m/s^2", "kappa": "1/m"}
#: Steady-state responses G(0) of :data:`OUTPUTS`, eqs. (1.21)-(1.24), (1.40).
STEADY_STATE_NAMES = ("S_y", "S_r", "S_beta", "S_a", "S_kappa")
#: Units of the steady-state responses (per rad of steer).
STEADY_STATE_UNITS = {"S_y": "m/s/rad", "S_r": "1/s", "S_beta": "1", "S_a": "m/s^2/rad",
                      "S_kappa": "1/(m rad)"}
#: Force-system coefficients, eqs. (1.7)-(1.8).
COEFFICIENT_NAMES = ("C_r", "C_beta", "C_delta", "D_r", "D_beta", "D_delta")

#: States of the path model (1.55), in order.
PATH_STATES = ("v_y", "r", "X", "Y", "psi")
#: Outputs of the path model, in order.
PATH_OUTPUTS = PATH_STATES + ("beta", "a_y", "kappa", "x_0", "y_0", "X_0", "Y_0")
#: Units of every named signal of the path model and its inputs.
SIGNAL_UNITS = dict(OUTPUT_UNITS, X="m", Y="m", psi="rad", x_0="m", y_0="m", X_0="m",
                    Y_0="m", v_x="m/s", delta="rad")


#: Engines of :func:`lazyveh_ctrl.simulate` and :func:`lazyveh_ctrl.follow_road`.
ENGINES = ("fast", "control", "scipy")
#: Feed-forward steering laws of :mod:`lazyveh_ctrl.steering`.
LAWS = ("static", "preview", "inverse")
#: Feedback designs of :func:`lazyveh_ctrl.follow_road` (None: open loop).
FEEDBACKS = (None, "lqr")
#: The standard tests of :mod:`lazyveh_ctrl.proving_ground` (``lazyveh-ctrl test NAME``).
PROVING_GROUND_TESTS = ("iso7401-step", "iso7401-sine", "iso4138", "iso3888-2", "fmvss126")
#: Where FMVSS 126's A comes from (:func:`lazyveh_ctrl.proving_ground.sine_with_dwell`'s
#: ``a_from``, ``lazyveh-ctrl test fmvss126 --a-from``).
FMVSS126_A_FROM = ("ramp", "steady")
#: The paths of the ISO 3888-2 test (:func:`lazyveh_ctrl.proving_ground.obstacle_avoidance`'s
#: ``path``, ``lazyveh-ctrl test iso3888-2 --path``).
ISO3888_2_PATHS = ("best", "s-curves")


#: Relative round-off allowed at a limit: a value that is at its limit (an
#: ``a_y`` of exactly ``a_y_max`` computed as :math:`v_x^2\kappa` from
#: :math:`v_x = \sqrt{a_{y,max}/\kappa}`) is within it.
LIMIT_RTOL = 1e-9
#: The one fraction of an oversteer car's critical speed up to which the
#: studies, the plots, the CLI's default speed lists and the report run it:
#: below it the steady-state gains are at most 1/(1 - 0.95^2), about 10 times
#: their low-speed values, so the runs stay in the chapter's lazy regime.
CRITICAL_FRACTION = 0.95
#: Default range of v_x of the inverse ICR [m/s] (:func:`lazyveh_ctrl.inverse_icr`): a
#: needed ICR whose speed falls outside it is infeasible (also the feasibility check's).
ICR_V_X_RANGE = (1.0, 60.0)
#: The package's longitudinal limits of :func:`lazyveh_ctrl.speed_profile.limit` (not
#: from the chapter): braking ``a_x_min`` = -3 m/s^2 (signed: braking is negative),
#: driving ``a_x_max`` = 2 m/s^2 and ``v_x_max`` = 30 m/s, the chapter's top speed. The
#: CLI's and the report's defaults.
LONGITUDINAL_LIMITS = {"a_x_min": -3.0, "a_x_max": 2.0, "v_x_max": 30.0}
#: Default steer limit [rad]: 30 deg, a road-car steer lock (not from the
#: chapter); the one default of the feasibility check, the inverse ICR, the
#: follow options and the CLI's ``--steer-max``.
DELTA_MAX = math.radians(30.0)
#: Default time step [s] of a simulation grid: :func:`lazyveh_ctrl.maneuvers.time_grid`,
#: :class:`lazyveh_ctrl.follow.FollowOptions` and the CLI's ``--dt``.
DT = 0.01
#: Default steer-rate limit [rad/s]: 30 deg/s at the road wheels, about
#: 500 deg/s at a 16:1 hand wheel (not from the chapter).
DELTA_RATE_MAX = math.radians(30.0)


#: The stated range [SI] of each limit a user sets (the CLI's limit flags are read
#: into it): the end at 0 excluded, the other end included. Generous physical bounds,
#: not defaults: 10 g = 98.1 m/s^2 of acceleration (a tire of mu <= 3, the largest of
#: :data:`lazyveh_ctrl.tires.TIRE_RANGES`, gives about 3 g), a steer of 90 deg, a
#: steer rate of 3600 deg/s (ten turns a second at the road wheels) and a lane
#: half-width of 1 km.
LIMIT_RANGES = {
    "a_y_max": (0.0, 98.1),
    "a_x_min": (-98.1, 0.0),
    "a_x_max": (0.0, 98.1),
    "delta_max": (0.0, math.pi / 2),
    "delta_rate_max": (0.0, math.radians(3600.0)),
    "lane_half_width": (0.0, 1000.0),
}


def finite_or_none(x):
    """A number for JSON: a float, or None where it is missing or not finite.

    Parameters
    ----------
    x : float, array_like or None
        A scalar, or an array (converted element by element to nested lists).

    Returns
    -------
    float, list or None
        ``None`` for ``None``, inf and nan (JSON has no inf), else the value
        as float (or a nested list of them for an array).

    Examples
    --------
    >>> finite_or_none(2), finite_or_none(float("inf")), finite_or_none([1.0, float("nan")])
    (2.0, None, [1.0, None])
    """
    if x is None:
        return None
    a = np.asarray(x, dtype=float)
    if a.ndim:
        return [finite_or_none(v) for v in a]
    v = float(a)
    return v if math.isfinite(v) else None


def no_negative_zero(obj):
    """A JSON document with each float ``x`` as ``x + 0.0``: no ``-0.0`` in the output.

    The one rule of every JSON the package writes (the CLI's ``--format json``
    and the report's ``numbers.json``); the only float it changes is -0.0.

    Parameters
    ----------
    obj : dict, list, tuple, float or other
        The document; dicts, lists and tuples are walked (tuples become lists).

    Examples
    --------
    >>> no_negative_zero({"v_y": -0.0, "x": [-0.0, 1.5, "a"]})
    {'v_y': 0.0, 'x': [0.0, 1.5, 'a']}
    """
    if isinstance(obj, float):
        return obj + 0.0
    if isinstance(obj, dict):
        return {k: no_negative_zero(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [no_negative_zero(v) for v in obj]
    return obj
