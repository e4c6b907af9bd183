r"""Beyond the linear tire: the nonlinear path model, its steady state and the handling diagram.

The chapter's path model (1.55) with the vehicle's tire law
(:class:`~lazyveh_ctrl.tires.Tire`: linear, Fiala or Pacejka) in place of the
linear forces (1.3):

.. math::

    m(\dot v_y + r v_x) = F_{y1}(\alpha_1) + F_{y2}(\alpha_2),\quad
    I_z\dot r = a_1F_{y1}(\alpha_1) - a_2F_{y2}(\alpha_2),

    \alpha_1 = \frac{v_y + a_1 r}{v_x} - \delta,\quad
    \alpha_2 = \frac{v_y - a_2 r}{v_x},

and :math:`\dot X, \dot Y, \dot\psi` as in (1.55). The slip angles keep the
chapter's small-angle form (1.2), (1.6), not :math:`\arctan(v_{yi}/v_x)`: so
with the linear law this *is* the linear path model, to rounding, and for
every law its linearisation at zero slip is :func:`~lazyveh_ctrl.lateral_plant`
exactly (each law has the slope :math:`-C_\alpha` there). The lateral
acceleration is :math:`a_y = (F_{y1} + F_{y2})/m`, eq. (1.10).

:func:`nonlinear_path_model` is the python-control system;
:func:`simulate_nonlinear` runs it through a maneuver with
:func:`scipy.integrate.solve_ivp`, the package's DOP853 or RK4 on floats, or
:func:`control.input_output_response`;
:func:`nonlinear_steady_state` solves the steady state for a speed and a steer
or a wanted :math:`a_y`; :func:`handling_diagram` gives
:math:`\delta - l\kappa` and the understeer gradient against :math:`a_y`, the
limit :math:`a_y` and the limit behaviour.

Steady state
------------
In a steady turn :math:`\dot v_y = \dot r = 0`, so :math:`a_y = r v_x` and
the axles carry :math:`F_{y1} = m a_y a_2/l`, :math:`F_{y2} = m a_y a_1/l`.
For a wanted :math:`a_y` each axle's slip follows by inverting its law on the
rising branch (:func:`lazyveh_ctrl.tires.slip_for_force`), and then

.. math::

    \delta - l\kappa = |\alpha_1| - |\alpha_2|,\quad \kappa = a_y/v_x^2,\quad
    v_y = a_2 r - v_x|\alpha_2|

(for a left turn). The steady states form a branch from straight driving up to
the limit :math:`a_{y,lim} = \min_i F_{yi,peak}\,l/(m\,a_{\bar\imath})`, where
the first axle reaches its peak force; with static loads and Fiala or
Pacejka tires of one friction coefficient both axles reach it together, at
:math:`\mu g`. For a given steer the branch is solved for :math:`a_y` by
safeguarded Newton steps, bracketed in :math:`[0, a_{y,lim})` and vectorised
over any array of speeds and steers (the quasi-steady states along a whole
maneuver in one call). Beyond the peaks lie drift equilibria (both axles
sliding, large body slip); they are not returned.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from .core.conventions import PATH_OUTPUTS, PATH_STATES, finite_or_none
from .core.integrate import (
    DIVERGENCE_BOUND,
    diverged,
    divergence_error,
    input_kinks,
    solve_ivp_options,
    solve_ivp_pieces,
)
from .core.model import GRAVITY, LINEAR_TIRE_A_Y
from .core.reprs import short_repr
from .errors import (
    MAX_BYTES,
    CriticalSpeedError,
    DivergenceError,
    ManeuverError,
    NoSteadyStateError,
    OperatingPointError,
    VehicleParameterError,
    check_memory,
    check_option,
    plain,
)
from .maneuvers import Maneuver, check_time_grid, time_grid
from .plant import (
    ROLL_INPUT,
    check_below_critical,
    check_speed,
    critical_speeds,
    explain_divergence,
    params_array,
    path_outputs,
    vehicle_params,
)
from .tires import (
    axle_forces,
    axle_law,
    axle_loads,
    axle_peak_forces,
    axle_slips_for_forces,
    axle_slopes,
    axle_stiffness,
    check_longitudinal_acceleration,
)
from .vehicle import Vehicle

if TYPE_CHECKING:
    import control as ct

__all__ = [
    "ENGINES",
    "HandlingDiagram",
    "NonlinearSteadyState",
    "handling_diagram",
    "nonlinear_engine",
    "nonlinear_path_model",
    "nonlinear_path_outputs",
    "nonlinear_rhs",
    "nonlinear_steady_state",
    "nonlinear_steady_turn_banked",
    "simulate_nonlinear",
    "tire_params",
]

#: Engines of :func:`simulate_nonlinear`.
ENGINES = ("dop853", "rk4", "scipy", "control")
_BEHAVIOUR_RTOL = 1e-9
_TIRE_KEYS = {"linear": (), "fiala": ("mu",),
              "pacejka": ("mu", "C_front", "E_front", "C_rear", "E_rear")}


# -- the plant -----------------------------------------------------------------------------

def tire_params(vehicle: Vehicle) -> dict[str, float]:
    r"""The tire's numbers as python-control ``params`` (only those its law uses).

    Parameters
    ----------
    vehicle : Vehicle
        The car.

    Returns
    -------
    dict
        ``mu`` (Fiala, Pacejka), ``C_front, E_front, C_rear, E_rear``
        (Pacejka), ``cg_height`` [m] (with load transfer). The Pacejka B is
        not a parameter: it follows from the cornering stiffness,
        :math:`B = C_\alpha/(C\mu F_z)`, so the slope at zero slip stays the
        vehicle's.
    """
    tire = vehicle.tire
    keys = _TIRE_KEYS[tire.model] + (("cg_height",) if tire.load_transfer else ())
    return {k: float(getattr(tire, k)) for k in keys}


def _law_kwargs(model: str, load_transfer: bool, params) -> dict:
    """Keyword arguments of the axle functions from python-control ``params``."""
    keys = _TIRE_KEYS[model] + (("cg_height",) if load_transfer else ())
    missing = [k for k in keys if k not in params]
    if missing:
        raise VehicleParameterError(
            f"params must hold every tire parameter of the {model} law "
            f"({', '.join(keys)}); missing {missing}")
    out = {"mu": params.get("mu") if model != "linear" else None,
           "cg_height": params["cg_height"] if load_transfer else None,
           "shape_c": None, "shape_e": None}
    if model == "pacejka":
        out["shape_c"] = (params["C_front"], params["C_rear"])
        out["shape_e"] = (params["E_front"], params["E_rear"])
    return out


def _slips(p, v_x, v_y, r, delta):
    """Slip angles of eqs. (1.2), (1.6), small-angle form, stacked on a last axis."""
    return np.stack(np.broadcast_arrays((v_y + p[1] * r) / v_x - delta,
                                        (v_y - p[2] * r) / v_x), axis=-1)


def nonlinear_rhs(model: str, params, law: dict, states, v_x, delta, a_x=0.0,
                  phi=None) -> np.ndarray:
    r"""Right-hand side of the nonlinear path model (numpy, vectorised).

    Parameters
    ----------
    model : {'linear', 'fiala', 'pacejka'}
        Tire law.
    params : array_like, shape (6,)
        Vehicle parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`).
    law : dict
        The keywords of :func:`lazyveh_ctrl.tires.axle_forces`
        (:meth:`lazyveh_ctrl.tires.Tire.law_params`).
    states : array_like, shape (5, ...)
        ``(v_y, r, X, Y, psi)``.
    v_x, delta, a_x : array_like
        Inputs [m/s], [rad], [m/s^2].
    phi : array_like, optional
        Road roll [rad], positive where the road falls to the right
        (:class:`lazyveh_ctrl.roads.Bank`): gravity along the road plane,
        :math:`-g\sin\phi` on :math:`\dot v_y` (eq. 1.12 with the roll, as
        the linear ``path_model(road_roll=True)``). The tire loads stay the
        flat road's (:math:`F_z \cos\phi` is taken as :math:`F_z`: a relative
        error of :math:`\phi^2/2`, 0.5 % at 0.1 rad). Default: flat.

    Returns
    -------
    ndarray, shape (5, ...)
        :math:`(\dot v_y, \dot r, \dot X, \dot Y, \dot\psi)`.
    """
    p = np.asarray(params, dtype=float)
    v_y, r, _, _, psi = states
    forces = axle_forces(model, p, _slips(p, v_x, v_y, r, delta), a_x=a_x, **law)
    f1, f2 = forces[..., 0], forces[..., 1]
    c, s = np.cos(psi), np.sin(psi)
    roll = 0.0 if phi is None else GRAVITY * np.sin(phi)
    return np.array([(f1 + f2) / p[0] - r * v_x - roll,
                     (p[1] * f1 - p[2] * f2) / p[3],
                     v_x * c - v_y * s, v_x * s + v_y * c, r * np.ones_like(c)])


def nonlinear_path_outputs(model: str, params, law: dict, v_x, delta, states, a_x=0.0,
                           outputs=None) -> np.ndarray:
    """Outputs of the nonlinear path model from states and inputs (numpy, vectorised).

    As :func:`lazyveh_ctrl.plant.path_outputs`, with the lateral acceleration
    of the tire law, :math:`a_y = (F_{y1} + F_{y2})/m` (eq. 1.10), in place of
    the linear (1.69).

    Parameters
    ----------
    model, params, law
        As :func:`nonlinear_rhs`.
    v_x, delta, a_x : array_like
        Inputs [m/s], [rad], [m/s^2], broadcast against the state components.
    states : array_like, shape (5, ...)
        ``(v_y, r, X, Y, psi)``.
    outputs : sequence of str, optional
        Names of :data:`lazyveh_ctrl.core.conventions.PATH_OUTPUTS`; default all.

    Returns
    -------
    ndarray, shape (len(outputs), ...)
    """
    names = PATH_OUTPUTS if outputs is None else tuple(outputs)
    rest = [n for n in names if n != "a_y"]
    x = np.asarray(states, dtype=float)
    p = np.asarray(params, dtype=float)
    out = np.empty((len(names),) + np.broadcast_shapes(x[0].shape, np.shape(v_x),
                                                       np.shape(delta)))
    if rest:
        part = path_outputs(p, v_x, delta, x, rest)
        for i, name in enumerate(rest):
            out[names.index(name)] = part[i]
    if "a_y" in names:
        # the law with its constants folded per axle (tires.axle_law): a few ulp from
        # axle_forces, and a tenth of its cost on a long run
        slips = _slips(p, v_x, x[0], x[1], delta)
        loads = axle_loads(p, a_x, law["cg_height"])
        stiff = axle_stiffness(p, a_x, law["cg_height"])
        shape_c = (None, None) if law["shape_c"] is None else law["shape_c"]
        shape_e = (None, None) if law["shape_e"] is None else law["shape_e"]
        f1, f2 = (axle_law(model, loads[..., i], law["mu"], stiff[..., i], shape_c[i],
                           shape_e[i])(slips[..., i]) for i in range(2))
        out[names.index("a_y")] = (f1 + f2) / p[0]
    return out


def nonlinear_path_model(vehicle: Vehicle, *, icr: bool = False, road_roll: bool = False,
                         name: str | None = None) -> ct.NonlinearIOSystem:
    r"""The path model (1.55) with the vehicle's tire law, as a python-control system.

    Parameters
    ----------
    vehicle : Vehicle
        The car; its :attr:`~lazyveh_ctrl.Vehicle.tire` gives the law.
    icr : bool
        Also output the ICR ``x_0, y_0, X_0, Y_0`` (see
        :func:`lazyveh_ctrl.path_model`).
    road_roll : bool
        Add the road-roll input ``phi`` [rad]
        (:data:`lazyveh_ctrl.plant.ROLL_INPUT`) after ``delta``, as
        ``path_model(road_roll=True)``: :math:`-g\sin\phi` on
        :math:`\dot v_y` (:func:`nonlinear_rhs`'s ``phi``; the tire loads
        stay the flat road's). ``a_y`` stays the tires' force over the mass,
        relative to the road plane.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        The signals of :func:`lazyveh_ctrl.path_model`: inputs ``v_x`` [m/s],
        ``delta`` [rad], ``phi`` [rad] with ``road_roll`` and, if the tire has
        a ``cg_height`` (load transfer), ``a_x`` [m/s^2]; states ``v_y, r, X,
        Y, psi``; outputs the states, ``beta, a_y, kappa`` (and the ICR).
        ``params`` are the vehicle's
        (:func:`lazyveh_ctrl.plant.vehicle_params`) and its tire's
        (:func:`tire_params`); the update and output functions read every one
        from ``params`` (no defaults), so ``params={"mu": 0.5}`` in
        ``ct.input_output_response`` drives the same car on a wetter road.
        The tire law itself is fixed when the system is built.

    Notes
    -----
    See the module docstring for the equations. At zero slip
    (:math:`v_y = r = \delta = 0`) its linearisation is
    :func:`~lazyveh_ctrl.lateral_plant` for every law. ``ct.linearize`` takes
    forward differences of step ``eps`` (1e-6 by default); the Fiala law has
    a :math:`|\tan\alpha|\tan\alpha` term, whose difference quotient is off
    by about :math:`C_\alpha\,\varepsilon/(3\mu F_z v_x)` relative, so pass
    ``eps=1e-10`` for agreement to 1e-9.

    Examples
    --------
    >>> import control as ct
    >>> from lazyveh_ctrl import Vehicle, lateral_plant
    >>> from lazyveh_ctrl.tires import Tire
    >>> car = Vehicle.from_preset("chapter").replace(tire=Tire("fiala", mu=0.9))
    >>> sys = nonlinear_path_model(car)
    >>> sys.input_labels, sys.params["mu"]
    (['v_x', 'delta'], 0.9)
    >>> lin = ct.linearize(sys, [0, 0, 0, 0, 0], [20.0, 0.0], eps=1e-10)
    >>> bool(abs(lin.A[:2, :2] - lateral_plant(car, 20.0).A).max() < 1e-5)
    True
    """
    import control as ct

    model = vehicle.tire.model
    transfer = vehicle.tire.load_transfer
    inputs = (["v_x", "delta"] + ([ROLL_INPUT] if road_roll else []) +
              (["a_x"] if transfer else []))
    outputs = PATH_OUTPUTS if icr else PATH_OUTPUTS[:-4]
    at = 3 if road_roll else 2  # a_x's input

    def updfcn(t, x, u, params):
        a_x = u[at] if transfer else 0.0
        return nonlinear_rhs(model, params_array(params), _law_kwargs(model, transfer, params),
                             x, u[0], u[1], a_x, phi=u[2] if road_roll else None)

    def outfcn(t, x, u, params):
        a_x = u[at] if transfer else 0.0
        return nonlinear_path_outputs(model, params_array(params),
                                      _law_kwargs(model, transfer, params), u[0], u[1], x,
                                      a_x, outputs)

    label = f"{vehicle.name or 'vehicle'}_{model}_path".replace(".", "p")
    return ct.nlsys(updfcn, outfcn, inputs=inputs, states=list(PATH_STATES),
                    outputs=list(outputs), params=dict(vehicle_params(vehicle),
                                                       **tire_params(vehicle)),
                    name=name or label)


# -- simulation ----------------------------------------------------------------------------

def is_saturating(vehicle: Vehicle) -> bool:
    """Whether a car runs on the saturating plant: the one linear-or-saturating rule.

    Parameters
    ----------
    vehicle : Vehicle
        The car.

    Returns
    -------
    bool
        False for the linear tire law (1.3), the chapter's model: eq. (1.14)
        in every kernel and the fast engine of
        :func:`~lazyveh_ctrl.simulation.simulate`. True for a saturating law
        (``vehicle.tire`` Fiala or Pacejka): the nonlinear path model (this
        module), whose forces and :math:`a_y = (F_{y1} + F_{y2})/m`
        (eq. 1.10) come from the tire.
        :func:`~lazyveh_ctrl.simulation.simulate` (which re-exports this),
        :func:`lazyveh_ctrl.laziness_map`, :func:`lazyveh_ctrl.compare_qss`
        and :func:`lazyveh_ctrl.follow_road` dispatch on it.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle
    >>> from lazyveh_ctrl.tires import Tire
    >>> car = Vehicle.from_preset("chapter")
    >>> is_saturating(car), is_saturating(car.replace(tire=Tire("fiala", mu=0.9)))
    (False, True)
    """
    return vehicle.tire.model != "linear"


def nonlinear_engine(vehicle: Vehicle, maneuver=None, solve_ivp_kwargs=None) -> str:
    """The default engine of the nonlinear path model (the saturating cars' dispatch rule).

    :func:`~lazyveh_ctrl.simulation.default_engine` returns it for a saturating
    car; :func:`simulate_nonlinear` runs it when given no ``engine``.

    Parameters
    ----------
    vehicle, maneuver, solve_ivp_kwargs
        As :func:`~lazyveh_ctrl.simulation.default_engine`.

    Returns
    -------
    str
        ``'dop853'``, or ``'scipy'`` for a stiff run, without a maneuver, with
        ``solve_ivp_kwargs``, or for the linear law (through this model a
        check against the exact fast engine, to about 1e-10).
    """
    if maneuver is None or solve_ivp_kwargs is not None or not is_saturating(vehicle):
        return "scipy"
    mans = [maneuver] if isinstance(maneuver, Maneuver) else list(maneuver)
    v = np.concatenate([m.v_x for m in mans])
    duration = max(float(m.time[-1] - m.time[0]) for m in mans)
    method, _ = solve_ivp_options(None, vehicle.params, v, duration)
    return "dop853" if method == "DOP853" else "scipy"


def simulate_nonlinear(vehicle: Vehicle, maneuver, *, timepts=None,
                       engine: str | None = None, solve_ivp_kwargs: dict | None = None,
                       outputs=None) -> ct.TimeResponseData:
    r"""Simulate the nonlinear path model through a maneuver, or a batch of them.

    The explicit entry of the saturating plant: :func:`lazyveh_ctrl.simulate`
    calls it for every car with a saturating tire (and gives the same
    signals as for a linear car); call it yourself for its ``a_x`` input and
    to run the law of one car on the linear tire through this model.

    Parameters
    ----------
    vehicle : Vehicle
        The car, with its tire law.
    maneuver : Maneuver or sequence of Maneuver
        The speed and steer histories. The initial state of each, if not
        given, is the nonlinear steady state (:func:`nonlinear_steady_state`)
        at its first speed and steer, at the origin with heading 0.
    timepts : array_like, optional
        Output times [s]. Default: a 0.01 s grid holding every breakpoint of
        every maneuver. The inputs are the maneuvers sampled there and linear
        in between, as in :func:`lazyveh_ctrl.simulate`.
    engine : {'dop853', 'rk4', 'scipy', 'control'}, optional
        Default :func:`nonlinear_engine`: ``'dop853'``,
        or ``'scipy'`` where the run is stiff or ``solve_ivp_kwargs`` are given.
        ``'dop853'``: the package's DOP853 on Python floats
        (:func:`lazyveh_ctrl.core.embedded.dop853`: error-controlled steps of
        about 0.1 s at :data:`DOP853_RTOL`, the samples from its 7th-order
        interpolant) with the tire law folded per axle
        (:func:`lazyveh_ctrl.tires.axle_law`), restarted at every kink of
        the inputs: within 5e-11 m of DOP853 at rtol 1e-13 on the chapter's
        steer ramp and 3e-8 m on limit steers that saturate the rear axle
        and spin the car, about 3 to 4 times the linear fast engine's time,
        one maneuver at a time (the tolerance is relative: on a 200 s run,
        4 km, 2e-7 m). A divergence is named at the first sample past the
        bound, from the interpolant of the step whose end passed it.
        :func:`scipy.integrate.solve_ivp` on :func:`nonlinear_rhs`, restarted
        at every kink of the inputs, with a batch integrated as one stacked
        system (one step sequence for all, so a batch that differs only in
        the scale of its inputs stays exactly scaled on the linear law); or
        the package's fixed-step RK4 (:func:`lazyveh_ctrl.core.integrate.rk4`,
        the closed-loop kernel's scheme) on Python floats with the same tire
        law (:func:`lazyveh_ctrl.tires.float_lateral_force`), its steps from
        the stiffness rule of the linear fast engine (at most 0.01 s and
        :math:`h\,\rho/v_x \le 0.25`,
        :func:`~lazyveh_ctrl.core.integrate.decay_rate_bound`): within 1e-7 m
        of DOP853 at rtol 1e-12 on the chapter's steer ramp and on limit
        maneuvers that saturate both axles, one maneuver at a time; or
        :func:`control.input_output_response` on :func:`nonlinear_path_model`,
        one maneuver at a time (a stiff run, where the explicit engines would
        take many Python-level steps, defaults to ``'scipy'``, which switches to
        LSODA).
    solve_ivp_kwargs : dict, optional
        Integrator options (default DOP853 with ``rtol=1e-12, atol=1e-13,
        max_step=0.05``).
    outputs : sequence of str, optional
        Outputs to keep, of :data:`lazyveh_ctrl.core.conventions.PATH_OUTPUTS`;
        default all of :func:`nonlinear_path_model`'s (without the ICR, which
        ``outputs`` may name).

    Returns
    -------
    control.TimeResponseData
        Inputs ``v_x, delta`` (and ``a_x`` with load transfer), states
        ``v_y, r, X, Y, psi``, outputs the states and ``beta, a_y, kappa`` (or
        ``outputs``), with ``a_y`` of the tire law. A sequence of maneuvers
        gives multi-trace data, arrays shaped (signal, trace, time).

    Raises
    ------
    OptionError
        Unknown engine or signal.
    NoSteadyStateError, CriticalSpeedError
        No steady state to start from (give the maneuver an ``x0``).
    DivergenceError
        ``|v_y|`` or ``|r|`` passed :data:`~lazyveh_ctrl.core.integrate.DIVERGENCE_BOUND`;
        the message gives the cause (:func:`lazyveh_ctrl.plant.divergence_cause`).

    Notes
    -----
    With load transfer the input :math:`a_x` is the slope of the speed
    history :math:`\dot v_x`, constant between breakpoints
    (:meth:`~lazyveh_ctrl.maneuvers.Maneuver.acceleration` at the samples); the
    :math:`-r v_y` of eq. (1.26) is left out, as in CommonRoad's single-track
    models, which load the axles with the acceleration input. The
    ``'control'`` engine receives :math:`a_x` as samples, linear in between,
    so it differs from ``'scipy'`` on the sample interval before a change of
    slope of :math:`v_x`; ``'dop853'`` and ``'rk4'`` read the loads with the
    :math:`a_x` of the sample interval each stage lies in, as ``'scipy'`` does. The fast
    engine of :func:`lazyveh_ctrl.simulate` (the exact discretisation) is
    for the linear model only; with the linear law this function equals it
    to about 1e-10. In a batch the integrator controls the root mean
    square of the error over all traces, so pass a ``rtol`` a little
    tighter than for one trace.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle, maneuvers
    >>> from lazyveh_ctrl.tires import Tire
    >>> car = Vehicle.from_preset("chapter").replace(tire=Tire("fiala", mu=0.9))
    >>> ramp = Maneuver([0.0, 2.0], [20.0, 20.0], [0.0, 0.02])
    >>> resp = simulate_nonlinear(car, ramp)
    >>> resp.outputs["a_y"].shape == resp.time.shape
    True
    >>> twice = Maneuver([0.0, 2.0], [20.0, 20.0], [0.0, 0.04])
    >>> simulate_nonlinear(car, [ramp, twice], outputs=["a_y"]).outputs["a_y"].shape
    (2, 201)
    """
    if engine is not None:
        check_option("engine", engine, ENGINES)
    if isinstance(maneuver, Maneuver):
        mans, multi = [maneuver], False
    elif (isinstance(maneuver, list | tuple) and maneuver
          and all(isinstance(m, Maneuver) for m in maneuver)):
        mans, multi = list(maneuver), True
    else:
        mans, multi = None, False
    if not isinstance(vehicle, Vehicle) or mans is None:
        raise TypeError("simulate_nonlinear takes one Vehicle and a Maneuver or a non-empty "
                        f"list of them, got {type(vehicle).__name__} and "
                        f"{type(maneuver).__name__}")
    names = list(PATH_OUTPUTS[:-4]) if outputs is None else (
        [outputs] if isinstance(outputs, str) else list(outputs))
    for n in names:
        check_option("outputs", n, PATH_OUTPUTS)
    t = time_grid(mans) if timepts is None else check_time_grid(timepts)
    sampled = [m.inputs(t) for m in mans]
    v_x = np.array([s[0] for s in sampled])
    delta = np.array([s[1] for s in sampled])                     # (trace, time)
    tire = vehicle.tire
    model, law, p = tire.model, tire.law_params(), vehicle.params
    cuts = input_kinks(t, *v_x, *delta)
    a_x = (np.array([m.acceleration(t) for m in mans]) if tire.load_transfer
           else np.zeros_like(v_x))
    if tire.load_transfer:
        check_longitudinal_acceleration(p, a_x, tire.cg_height, "a_x (the slope of v_x)")
    if engine is None:
        engine = nonlinear_engine(vehicle, mans, solve_ivp_kwargs)
    x0 = _initial_states(vehicle, mans, v_x[:, 0], delta[:, 0], a_x[:, 0])
    labels = [f"{vehicle.name or 'vehicle'}: {m.name or 'maneuver'}" for m in mans]
    # a stiff car (a tiny, very stiff one) on LSODA: the tire's slope at zero slip, the
    # cornering stiffness, is its largest
    method, kwargs = solve_ivp_options(solve_ivp_kwargs, p, v_x, t[-1] - t[0])
    try:
        if engine == "dop853":
            # each trace restarted at its own kinks: a trace of a batch is the trace alone
            states = np.stack([_run_dop853(vehicle, t, v_x[i], delta[i], a_x[i], x0[i],
                                           input_kinks(t, v_x[i], delta[i]) if multi else cuts,
                                           labels[i]) for i in range(len(mans))], axis=1)
        elif engine == "rk4":
            states = np.stack([_run_rk4(vehicle, t, v_x[i], delta[i], a_x[i], x0[i], labels[i])
                               for i in range(len(mans))], axis=1)
        elif engine == "scipy":
            states = _run_scipy(model, p, law, t, v_x, delta, a_x, cuts, x0, method, kwargs,
                                labels)
        else:
            states = np.stack([_run_control(vehicle, t, v_x[i], delta[i], a_x[i], x0[i],
                                            method, kwargs, labels[i])
                               for i in range(len(mans))], axis=1)
    except DivergenceError as exc:
        raise explain_divergence(exc, [vehicle] * len(mans), labels, t, v_x) from None
    out = nonlinear_path_outputs(model, p, law, v_x, delta, states, a_x, names)
    inputs = np.array([v_x, delta] + ([a_x] if tire.load_transfer else []))
    if not multi:
        out, states, inputs = out[:, 0], states[:, 0], inputs[:, 0]
    import control as ct

    return ct.TimeResponseData(
        t, out, states, inputs, issiso=False, output_labels=names,
        state_labels=list(PATH_STATES),
        input_labels=["v_x", "delta"] + (["a_x"] if tire.load_transfer else []),
        title=f"simulate_nonlinear ({engine}, {model} tire)",
        sysname=labels[0] if not multi else "batch", multi_trace=multi,
        trace_labels=labels if multi else None)


def _initial_states(vehicle, mans, v0, d0, a0) -> np.ndarray:
    """Initial states (trace, 5): each maneuver's x0, else its nonlinear steady state."""
    x0 = np.zeros((len(mans), 5))
    default = np.array([m.x0 is None for m in mans])
    for i in np.nonzero(~default)[0]:
        x0[i] = mans[i].x0
    for a in np.unique(a0[default]):                 # one vectorised solve per load state
        idx = np.nonzero(default & (a0 == a))[0]
        if not np.any(d0[idx]):
            # straight driving (what nonlinear_steady_state gives at zero steer), with its
            # checks of the speeds, the loads and the critical speed
            v, ax, _, _ = _setup(vehicle, v0[idx], float(a), single=False)
            _critical_check(vehicle, float(np.max(v)), ax)
            continue
        ss = nonlinear_steady_state(vehicle, v0[idx], d0[idx], a_x=float(a))
        x0[idx, 0], x0[idx, 1] = ss.v_y, ss.r
    return x0


def _run_rk4(vehicle, t, v_x, delta, a_x, x0, label):
    """States (5, time) of one trace by the package's RK4 on Python floats (engine 'rk4').

    The steps are those of the linear fast engine's stiffness rule
    (:func:`lazyveh_ctrl.core.integrate.decay_rate_bound`, the slope at zero
    slip being each law's largest), the same count in every sample interval;
    the inputs are read at the stage times, exactly (linear in between), the
    axle loads with the ``a_x`` of the interval each stage belongs to.
    """
    from . import tires
    from .core.closedloop import STAGE_BYTES, stage_times
    from .core.integrate import _substeps, rk4

    p = vehicle.params
    m = int(np.max(_substeps(p[None], t, v_x[None], None)))
    n_f = 2.0 * m * (t.size - 1) + 1
    check_memory("the rk4 engine's stages", n_f * STAGE_BYTES,
                 f"{n_f:.3g} stages x {STAGE_BYTES} B: {m} RK4 steps per sample")
    ts = stage_times(t, m)
    vs = np.interp(ts, t, v_x).tolist()
    ds = np.interp(ts, t, delta).tolist()
    mass, a1, a2, iz = (float(q) for q in p[:4])
    tire = vehicle.tire
    force = tires.float_lateral_force(tire.model)
    mu = tire.mu
    c1, c2 = (None, None) if tire.shape_c is None else (float(q) for q in tire.shape_c)
    e1, e2 = (None, None) if tire.shape_e is None else (float(q) for q in tire.shape_e)
    if tire.load_transfer:
        # stage j of steps starting there (slots 0-2) and of the step ending there (slot 3)
        j = np.arange(ts.size)
        ax = np.asarray(a_x, dtype=float)[:-1]
        rows = [np.minimum((j // 2) // m, ax.size - 1), np.maximum(j - 1, 0) // 2 // m]
        axle = [(tires.axle_loads(p, ax[r], tire.cg_height).tolist(),
                 tires.axle_stiffness(p, ax[r], tire.cg_height).tolist()) for r in rows]
    else:
        loads = tires.axle_loads(p).tolist()
        stiff = tires.axle_stiffness(p).tolist()

    def rhs(x, j, slot):
        vy, r, _, _, psi = x
        vx = vs[j]
        if tire.load_transfer:
            (f_z1, f_z2), (k1, k2) = (q[j] for q in axle[slot == 3])
        else:
            (f_z1, f_z2), (k1, k2) = loads, stiff
        # eqs. (1.2), (1.6) in small-angle form, the axle forces, eq. (1.55)
        f1 = force((vy + a1 * r) / vx - ds[j], f_z1, mu, k1, c1, e1)
        f2 = force((vy - a2 * r) / vx, f_z2, mu, k2, c2, e2)
        c, s = math.cos(psi), math.sin(psi)
        return ((f1 + f2) / mass - r * vx, (a1 * f1 - a2 * f2) / iz,
                vx * c - vy * s, vx * s + vy * c, r), None

    def stage(x, k, c):
        x0, x1, x2, x3, x4 = x
        k0, k1, k2, k3, k4 = k
        return x0 + k0 * c, x1 + k1 * c, x2 + k2 * c, x3 + k3 * c, x4 + k4 * c

    def advance(x, k1, k2, k3, k4, h6):  # written out: a generator costs twice as much
        x0, x1, x2, x3, x4 = x
        a0, a1, a2, a3, a4 = k1
        b0, b1, b2, b3, b4 = k2
        c0, c1, c2, c3, c4 = k3
        d0, d1, d2, d3, d4 = k4
        return (((b0 + c0) * 2.0 + a0 + d0) * h6 + x0, ((b1 + c1) * 2.0 + a1 + d1) * h6 + x1,
                ((b2 + c2) * 2.0 + a2 + d2) * h6 + x2, ((b3 + c3) * 2.0 + a3 + d3) * h6 + x3,
                ((b4 + c4) * 2.0 + a4 + d4) * h6 + x4)

    out = np.empty((5, t.size))
    last = [0]

    def record(n, x, _):
        if not (abs(x[0]) <= DIVERGENCE_BOUND and abs(x[1]) <= DIVERGENCE_BOUND):
            raise divergence_error(label, float(t[n]), x[:2])
        out[:, n] = x
        last[0] = n

    steps = np.repeat(np.diff(t) / m, m).tolist()
    try:
        rk4(rhs, tuple(float(q) for q in x0), steps, record, stage=stage, advance=advance,
            substeps=m)
    except (OverflowError, ValueError) as exc:  # math.cos(inf) inside a sample's steps
        if isinstance(exc, DivergenceError):
            raise
        n = min(last[0] + 1, t.size - 1)
        raise divergence_error(label, float(t[n]), (math.inf, math.inf)) from None
    return out


#: Tolerances of the ``'dop853'`` engine: the local error of each step against
#: ``DOP853_ATOL + DOP853_RTOL |x|`` per state ``(v_y, r, X, Y, psi)`` [m/s, rad/s, m, m,
#: rad], the floor at 0.1 m/s, 0.01 rad/s, 1 m and 0.01 rad. Within 3e-8 m of DOP853 at
#: rtol 1e-13 on the chapter's maneuvers and on limit steers that spin the car
#: (``tests/test_nonlinear.py``); 1e-9 gives 2e-7 m there, 1e-11 3e-9 m at 1.2 to 1.5
#: times the cost.
DOP853_RTOL = 1e-10
DOP853_ATOL = (1e-11, 1e-12, 1e-10, 1e-10, 1e-12)
#: Most sample intervals the ``'dop853'`` engine integrates before writing their samples.
_DOP853_PART = 4096


def _run_dop853(vehicle, t, v_x, delta, a_x, x0, cuts, label, rtol=None):
    """States (5, time) of one trace by DOP853 on Python floats (engine ``'dop853'``).

    :func:`lazyveh_ctrl.core.embedded.dop853` on eq. (1.55) with the tire law
    (:func:`lazyveh_ctrl.tires.axle_law` on floats), restarted at every kink of
    the inputs (``cuts``), which are linear in between, the loads with the
    ``a_x`` of the piece; the samples from the method's 7th-order interpolant.
    """
    from . import tires
    from .core import embedded

    p = vehicle.params
    mass, a1, a2, iz = (float(q) for q in p[:4])
    tire = vehicle.tire
    shape_c = (None, None) if tire.shape_c is None else tire.shape_c
    shape_e = (None, None) if tire.shape_e is None else tire.shape_e
    laws: dict = {}

    def axle_laws(ax):
        hit = laws.get(ax)
        if hit is None:
            loads = tires.axle_loads(p, ax, tire.cg_height).tolist()
            stiff = tires.axle_stiffness(p, ax, tire.cg_height).tolist()
            laws[ax] = hit = tuple(tires.axle_law(tire.model, loads[i], tire.mu, stiff[i],
                                                  shape_c[i], shape_e[i], floats=True)
                                   for i in range(2))
        return hit

    passed = [None, None]  # the last state the check passed, and its time

    def check(time, x):
        if not (abs(x[0]) <= DIVERGENCE_BOUND and abs(x[1]) <= DIVERGENCE_BOUND):
            error = divergence_error(label, time, x[:2])
            error.end_state = x
            raise error
        passed[:] = time, x

    def first_sample_past(exc):
        # where a step's end passed the bound: the first sample past it, from the steps'
        # interpolants (as 'rk4' and 'scipy' find it), else the step's end
        if not len(steps):
            return exc
        end = steps.t[-1] + steps.h[-1]
        x_end = exc.end_state if exc.time == end else passed[1] if passed[0] == end else None
        k = int(np.searchsorted(t, end, side="right"))
        if x_end is None or k <= written + 1:
            return exc
        vals = embedded.dense_values(steps.dense(x_end), t[written + 1:k])
        bad = np.flatnonzero(~((np.abs(vals[0]) <= DIVERGENCE_BOUND)
                               & (np.abs(vals[1]) <= DIVERGENCE_BOUND)))
        if not bad.size:
            return exc
        i = written + 1 + int(bad[0])
        return divergence_error(label, float(t[i]), vals[:2, bad[0]])

    out = np.empty((5, t.size))
    out[:, 0] = x0
    x = tuple(float(q) for q in x0)
    h = None
    cos, sin = math.cos, math.sin
    steps = embedded.Steps()
    written = 0  # the samples up to here are in out
    # a long piece in parts of at most _DOP853_PART samples (one restart each)
    cuts = np.union1d(cuts, np.arange(0, t.size, _DOP853_PART))

    def write(b):
        # the samples after `written` up to b from the collected steps' interpolants (a
        # piece's end is the next step's start: its state exactly); b from the state
        if b - written > 1:
            out[:, written + 1:b] = embedded.dense_values(steps.dense(x), t[written + 1:b])
        out[:, b] = x
        steps.clear()

    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        ta, span = float(t[a]), float(t[b] - t[a])
        va, da = float(v_x[a]), float(delta[a])
        vs, ds = float(v_x[b] - v_x[a]) / span, float(delta[b] - delta[a]) / span
        front, rear = axle_laws(float(a_x[a]))

        def rhs(time, vy, r, X, Y, psi, ta=ta, va=va, vs=vs, da=da, ds=ds, front=front,
                rear=rear):
            # inputs linear on the piece; eqs. (1.2), (1.6) small-angle, the axle forces,
            # eq. (1.55)
            tau = time - ta
            vx = va + vs * tau
            f1 = front((vy + a1 * r) / vx - (da + ds * tau))
            f2 = rear((vy - a2 * r) / vx)
            c, s = cos(psi), sin(psi)
            return ((f1 + f2) / mass - r * vx, (a1 * f1 - a2 * f2) / iz,
                    vx * c - vy * s, vx * s + vy * c, r)

        try:
            _, x, h = embedded.dop853(rhs, ta, float(t[b]), x, h0=h, check=check,
                                      rtol=DOP853_RTOL if rtol is None else rtol,
                                      atol=DOP853_ATOL, into=steps, dense=b - a > 1)
        except DivergenceError as exc:
            raise first_sample_past(exc) from None
        except (OverflowError, ValueError, ZeroDivisionError):
            raise divergence_error(label, ta, (math.inf, math.inf)) from None
        except RuntimeError as exc:  # the step control gave up (max steps, step collapse)
            raise ManeuverError(f"{label}: the 'dop853' engine stopped: {exc}; "
                                f"engine='scipy' runs it with solve_ivp's own step "
                                f"control") from None
        # the stages wait in memory for their samples: written every _DOP853_PART samples
        if b - written >= _DOP853_PART or b == t.size - 1:
            write(b)
            written = b
    return out


def _run_scipy(model, p, law, t, v_x, delta, a_x, cuts, x0, method, kwargs, labels):
    """States (5, trace, time) of the batch, integrated as one stacked system."""
    n = v_x.shape[0]

    def rhs(time, x, t_a, v_a, v_s, d_a, d_s, ax):
        # Inputs are linear on a kink-free piece: value at its start plus slope.
        return nonlinear_rhs(model, p, law, x.reshape(5, n), v_a + v_s * (time - t_a),
                             d_a + d_s * (time - t_a), ax).ravel()

    def event(time, x, *args):
        return DIVERGENCE_BOUND - np.max(np.abs(x[:2 * n]))

    event.terminal = True

    def piece(a, b):
        span = t[b] - t[a]
        return (t[a], v_x[:, a], (v_x[:, b] - v_x[:, a]) / span, delta[:, a],
                (delta[:, b] - delta[:, a]) / span, a_x[:, a])

    def diverged_trace(time, x):
        hit = x.reshape(5, n)[:2]
        i = int(np.argmax(np.max(np.abs(hit), axis=0)))
        return divergence_error(labels[i], time, hit[:, i])

    if method in ("Radau", "BDF") and n > 1 and "jac_sparsity" not in kwargs:
        # the traces are independent: a block-diagonal Jacobian, 25 entries per trace
        from scipy.sparse import csr_array, eye_array, kron

        kwargs = dict(kwargs, jac_sparsity=csr_array(kron(np.ones((5, 5)), eye_array(n))))
    out = solve_ivp_pieces(rhs, t, cuts, x0.T.ravel(), piece, on_event=diverged_trace,
                           method=method, events=event, **kwargs)
    return out.reshape(5, n, t.size)


def _run_control(vehicle, t, v_x, delta, a_x, x0, method, kwargs, label):
    import control as ct

    sys = nonlinear_path_model(vehicle)
    u = np.vstack([v_x, delta] + ([a_x] if vehicle.tire.load_transfer else []))
    resp = ct.input_output_response(sys, t, u, x0, solve_ivp_method=method,
                                    solve_ivp_kwargs=dict(kwargs, events=diverged))
    if not resp.success:
        raise RuntimeError(f"python-control integration failed: {resp.message}")
    if resp.time.size < t.size:
        raise divergence_error(label, float(resp.time[-1]), resp.states[:2, -1])
    return resp.states


# -- steady state --------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class NonlinearSteadyState:
    r"""A steady turn of the nonlinear model (see :func:`nonlinear_steady_state`).

    Every array has the shape of the steer or lateral acceleration asked for
    (a float for a scalar); per-axle arrays add a last axis (front, rear).

    Attributes
    ----------
    vehicle : Vehicle
    v_x : float or ndarray
        Forward speed [m/s] (an array, of the shape of the others, when
        speeds were given as one).
    a_x : float
        Longitudinal acceleration of the load transfer [m/s^2].
    delta : ndarray
        Steer angle [rad].
    v_y : ndarray
        Lateral velocity [m/s].
    r : ndarray
        Yaw rate [rad/s].
    beta : ndarray
        Side-slip :math:`v_y/v_x` [rad], eq. (1.19).
    a_y : ndarray
        Lateral acceleration :math:`r v_x` [m/s^2], eq. (1.20).
    kappa : ndarray
        Path curvature :math:`r/v_x` [1/m], eq. (1.38).
    alpha : ndarray, shape (..., 2)
        Slip angles of the axles [rad], eq. (1.2).
    F_y : ndarray, shape (..., 2)
        Lateral forces of the axles [N].
    F_z : ndarray, shape (2,)
        Axle loads [N].
    A : ndarray, shape (..., 2, 2)
        State matrix of the lateral states ``(v_y, r)`` linearised at this
        steady state (the local tire slopes in place of :math:`-C_\alpha`).
    B : ndarray, shape (..., 2)
        Its input column for :math:`\delta`.
    stable : ndarray of bool
        Whether both eigenvalues of ``A`` have a negative real part.
    """

    vehicle: Vehicle
    v_x: float | np.ndarray
    a_x: float
    delta: np.ndarray
    v_y: np.ndarray
    r: np.ndarray
    beta: np.ndarray
    a_y: np.ndarray
    kappa: np.ndarray
    alpha: np.ndarray
    F_y: np.ndarray
    F_z: np.ndarray
    A: np.ndarray
    B: np.ndarray
    stable: np.ndarray

    def __repr__(self) -> str:
        return short_repr(self, "vehicle", "v_x", "a_x", "delta", "a_y", "beta", "stable")


def _setup(vehicle: Vehicle, v_x, a_x, *, single: bool = True):
    v = check_speed(v_x, single=single)
    if not single and np.ndim(v) == 0:
        v = float(v)
    tire = vehicle.tire
    a = float(check_longitudinal_acceleration(vehicle.params, a_x, tire.cg_height))
    law = tire.law_params()
    return v, a, tire.model, law


def _limits(vehicle: Vehicle, model: str, law: dict, a_x: float):
    """Limit a_y of each axle [m/s^2] (inf for the linear law) and the peak forces."""
    m, a1, a2 = vehicle.params[:3]
    ell = a1 + a2
    peaks = axle_peak_forces(model, vehicle.params, a_x=a_x, **law)
    return peaks * ell / (m * np.array([a2, a1])), peaks


def _branch(vehicle: Vehicle, model: str, law: dict, a_x: float, a_y_abs):
    r"""Slip magnitudes, slopes and :math:`d(\delta - l\kappa)/da_y` on the grip branch."""
    m, a1, a2 = vehicle.params[:3]
    ell = a1 + a2
    a = np.asarray(a_y_abs, dtype=float)
    share = m * np.array([a2, a1]) / ell                     # dF_yi/da_y
    _, peaks = _limits(vehicle, model, law, a_x)
    need = a[..., None] * share
    # A demand within rounding of the peak is the peak (the inverse's cube root would
    # magnify the rounding).
    need = np.where(need >= peaks * (1 - 1e-14), peaks, need)
    slips = axle_slips_for_forces(model, vehicle.params, need, a_x=a_x, **law)
    slopes = axle_slopes(model, vehicle.params, -slips, a_x=a_x, **law)
    with np.errstate(divide="ignore", invalid="ignore"):    # inf (nan) at the peak(s)
        rate = share / -slopes                                # d|alpha_i|/da_y
        gradient = rate[..., 0] - rate[..., 1]
    return slips, slopes, gradient


def _critical_check(vehicle: Vehicle, v: float, a_x: float) -> None:
    """CriticalSpeedError at or above the small-slip critical speed (at the loads of a_x)."""
    p = vehicle.params.copy()
    p[4:6] = axle_stiffness(p, a_x, vehicle.tire.cg_height)
    check_below_critical(v, critical_speeds(p), who=f"vehicle {vehicle.name or '(unnamed)'}",
                         why="for a steady state at a given steer")


def _folds(vehicle, model, law, a_x, v, a_lim) -> np.ndarray:
    r"""Where the branch's :math:`d\delta/da_y = l/v_x^2 + UG` first falls to 0, per speed.

    ``v`` is an array of speeds [m/s]; the result has its shape, ``a_lim`` where
    the slope stays positive up to the limit (an understeering car). The
    understeer gradient does not depend on the speed, so it is tabulated
    once; each speed's first sign change is then bisected to 1e-14 a_lim.
    """
    ell = vehicle.wheelbase
    speeds, where = np.unique(np.asarray(v, dtype=float), return_inverse=True)
    u = np.concatenate([np.linspace(0.0, 1.0, 401)[1:-1], 1 - np.geomspace(1e-3, 1e-13, 21)])
    grid = a_lim * u
    _, _, gradient = _branch(vehicle, model, law, a_x, grid)
    k_v = ell / speeds**2
    # First grid point where l/v^2 + UG is not > 0 (nan counts): where the running
    # minimum of UG (nan as -inf) first reaches -l/v^2, found for all speeds at once.
    running = np.minimum.accumulate(np.where(np.isnan(gradient), -np.inf, gradient))
    first = np.searchsorted(-running, k_v, side="left")
    folds = np.full(speeds.shape, a_lim)
    has = first < grid.size
    if has.any():
        k = first[has]
        lo = np.where(k == 0, 0.0, grid[np.maximum(k - 1, 0)])
        hi = grid[k]
        c = k_v[has]
        for _ in range(200):
            if np.all(hi - lo <= 1e-14 * a_lim):
                break
            mid = 0.5 * (lo + hi)
            rising = c + _branch(vehicle, model, law, a_x, mid)[2] > 0
            lo, hi = np.where(rising, mid, lo), np.where(rising, hi, mid)
        folds[has] = 0.5 * (lo + hi)
    return folds[where].reshape(np.shape(v))


def _steer_limits(vehicle, model, law, a_x, v, a_lim) -> tuple[np.ndarray, np.ndarray]:
    """The a_y [m/s^2] and steer [rad] of the largest steady-state steer at each speed v."""
    v = np.asarray(v, dtype=float)
    if not math.isfinite(a_lim):
        return np.full(v.shape, math.inf), np.full(v.shape, math.inf)
    a_top = _folds(vehicle, model, law, a_x, v, a_lim)
    slips = _branch(vehicle, model, law, a_x, a_top)[0]
    return a_top, vehicle.wheelbase * a_top / v**2 + slips[..., 0] - slips[..., 1]


def _steer_limit(vehicle, model, law, a_x, v, a_lim) -> tuple[float, float]:
    """The a_y [m/s^2] and steer [rad] of the largest steady-state steer at v (below v_c)."""
    a_top, d_top = _steer_limits(vehicle, model, law, a_x, v, a_lim)
    return float(a_top), float(d_top)


def _solve_steer(vehicle, model, law, a_x, v, d_abs, a_top, d_top, a_lim) -> np.ndarray:
    r"""The :math:`|a_y|` on the grip branch that each steer magnitude needs at its speed.

    Solves :math:`l a/v_x^2 + |\alpha_1|(a) - |\alpha_2|(a) = |\delta|` on
    :math:`[0, a_{top}]`, where the left side rises. The branch does not
    depend on the speed, so it is tabulated once on a grid dense near the
    limit; a vectorised bisection on the interpolated table gives a start
    within a grid cell, and Newton steps on the exact branch (with the
    understeer gradient as the slope, kept inside the bracket, else
    bisection) end it to 1e-14 :math:`a_{lim}`. Arrays broadcast; every
    :math:`|\delta| \le \delta_{top}`.
    """
    ell = vehicle.wheelbase
    k_v = ell / v**2
    u = np.concatenate([np.linspace(0.0, 1.0, 2001)[:-1], 1 - np.geomspace(1e-4, 1e-14, 41)])
    grid = a_lim * u
    slips = _branch(vehicle, model, law, a_x, grid)[0]
    table = slips[:, 0] - slips[:, 1]
    lo, hi = np.zeros(d_abs.shape), np.broadcast_to(a_top, d_abs.shape).astype(float)
    # The table only gives the start (2^-40 of the bracket, below its interpolation error).
    t_lo, t_hi = lo.copy(), hi.copy()
    for _ in range(40):
        mid = 0.5 * (t_lo + t_hi)
        low = k_v * mid + np.interp(mid, grid, table) < d_abs
        t_lo, t_hi = np.where(low, mid, t_lo), np.where(low, t_hi, mid)
    a = 0.5 * (t_lo + t_hi)
    active = np.ones(d_abs.shape, dtype=bool)
    for _ in range(100):
        slips, _, gradient = _branch(vehicle, model, law, a_x, a)
        f = k_v * a + slips[..., 0] - slips[..., 1] - d_abs
        # Done where the residual is at rounding level: near an oversteering car's fold
        # the slope vanishes and rounding alone would keep the steps above the tolerance.
        noise = 8 * np.finfo(float).eps * (k_v * a + slips[..., 0] + slips[..., 1] + d_abs)
        active &= np.abs(f) > noise
        lo, hi = np.where(f < 0, a, lo), np.where(f > 0, a, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            new = a - f / (k_v + gradient)
        # Closed bounds: a converged step that rounds onto a bound is kept, not bisected.
        new = np.where((new >= lo) & (new <= hi), new, 0.5 * (lo + hi))
        active &= ~(np.abs(new - a) <= 1e-14 * a_lim)
        a = np.where(active, new, a)
        if not active.any():
            break
    a = np.where(d_abs == 0, 0.0, a)
    return np.where(d_abs == d_top, a_top, a)


def _states(vehicle, model, law, a_x, v, a_y):
    """The steady state at signed lateral accelerations on the grip branch."""
    m, a1, a2, iz = vehicle.params[:4]
    ell = a1 + a2
    a = np.asarray(a_y, dtype=float)
    sign = np.where(a < 0, -1.0, 1.0)
    slips, slopes, _ = _branch(vehicle, model, law, a_x, np.abs(a))
    alpha = -sign[..., None] * slips
    r = a / v
    v_y = v * alpha[..., 1] + a2 * r
    delta = ell * r / v + sign * (slips[..., 0] - slips[..., 1])
    forces = axle_forces(model, vehicle.params, alpha, a_x=a_x, **law)
    s1, s2 = slopes[..., 0], slopes[..., 1]
    mat = np.empty(a.shape + (2, 2))
    mat[..., 0, 0] = (s1 + s2) / (m * v)
    mat[..., 0, 1] = (a1 * s1 - a2 * s2) / (m * v) - v
    mat[..., 1, 0] = (a1 * s1 - a2 * s2) / (iz * v)
    mat[..., 1, 1] = (a1**2 * s1 + a2**2 * s2) / (iz * v)
    col = np.stack([-s1 / m, -a1 * s1 / iz], axis=-1)
    trace = mat[..., 0, 0] + mat[..., 1, 1]
    det = mat[..., 0, 0] * mat[..., 1, 1] - mat[..., 0, 1] * mat[..., 1, 0]
    loads = axle_loads(vehicle.params, a_x, vehicle.tire.cg_height)
    scalar = a.ndim == 0
    pick = (lambda x: float(x)) if scalar else (lambda x: x)
    return NonlinearSteadyState(
        vehicle=vehicle, v_x=v, a_x=a_x, delta=pick(delta), v_y=pick(v_y), r=pick(r),
        beta=pick(v_y / v), a_y=pick(a), kappa=pick(r / v), alpha=alpha, F_y=forces,
        F_z=loads, A=mat, B=col, stable=(trace < 0) & (det > 0) if not scalar
        else bool((trace < 0) & (det > 0)))


def _as_array(value, name: str, unit: str) -> np.ndarray:
    if isinstance(value, bool | str):
        raise OperatingPointError(f"{name} must be a number or array in {unit}, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise OperatingPointError(
            f"{name} must be a number or array in {unit}, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise OperatingPointError(f"{name} must be finite {unit}, got {plain(value)}")
    return arr


def nonlinear_steady_state(vehicle: Vehicle, v_x, delta=None, *, a_y=None,
                           a_x=0.0) -> NonlinearSteadyState:
    r"""The steady turn of the nonlinear model at a speed and a steer, or a wanted a_y.

    Parameters
    ----------
    vehicle : Vehicle
        The car, with its tire law.
    v_x : float or array_like
        Forward speed(s) [m/s], within :data:`lazyveh_ctrl.plant.SPEED_RANGE`;
        an array broadcasts against ``delta`` or ``a_y`` (one steady state
        per pair, e.g. the quasi-steady states along a maneuver).
    delta : float or array_like, optional
        Steer angle(s) [rad]. Give this or ``a_y``.
    a_y : float or array_like, optional
        Wanted lateral acceleration(s) [m/s^2], :math:`|a_y| < a_{y,lim}`.
    a_x : float
        Longitudinal acceleration [m/s^2] that moves load between the axles
        (needs the tire's ``cg_height``; default 0, the static loads). With
        it the result is the quasi-steady state at that instant.

    Returns
    -------
    NonlinearSteadyState
        On the grip branch (both axles below their peak force), the one
        reached from straight driving: for a steer, the smallest
        :math:`|a_y|` that gives it. Its arrays have the broadcast shape of
        ``v_x`` and ``delta`` (or ``a_y``); its ``v_x`` is a float for a
        scalar speed.

    Raises
    ------
    NoSteadyStateError
        For a steer beyond the largest one the branch reaches (the limit, or
        the fold of an oversteering car where the steady state turns
        unstable), or an :math:`|a_y|` at or beyond :math:`a_{y,lim}`; the
        message names the speed and the limit (of the first such pair).
    CriticalSpeedError
        For a steer at or above the small-slip critical speed (the branch
        then starts with the wrong sign). A wanted ``a_y`` is solved at any
        speed (the steady state is then unstable).
    OperatingPointError
        A bad speed, steer, a_y or a_x, both or neither of delta and a_y, or
        shapes of ``v_x`` and ``delta``/``a_y`` that do not broadcast.

    Notes
    -----
    See the module docstring. With the linear law the branch is the
    straight line :math:`\delta = (l/v_x^2 + K l)\,a_y` and the result equals
    :func:`~lazyveh_ctrl.steady_state_gains` times :math:`\delta`. For the
    other laws :math:`|a_y|` solves :math:`l|a_y|/v_x^2 + |\alpha_1| -
    |\alpha_2| = |\delta|` in :math:`[0, a_{y,fold}]`, where
    :math:`a_{y,fold} \le a_{y,lim}` is where :math:`d\delta/da_y` first
    vanishes (:math:`\det A = 0`) and the left side rises: the branch, which
    does not depend on the speed, is tabulated once, and safeguarded Newton
    steps on the exact branch, vectorised over every pair, end the solve to
    1e-14 :math:`a_{y,lim}`.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle, steady_state_gains
    >>> from lazyveh_ctrl.tires import Tire
    >>> car = Vehicle.from_preset("chapter").replace(tire=Tire("fiala", mu=0.9))
    >>> ss = nonlinear_steady_state(car, 20.0, a_y=8.0)
    >>> round(ss.delta, 4), ss.stable
    (0.0975, True)
    >>> round(8.0 / float(steady_state_gains(car, 20.0, "a_y")), 4)  # the linear tire's steer
    0.0767
    >>> nonlinear_steady_state(car, [10.0, 20.0], 0.05).a_y.round(3).tolist()  # two speeds
    [1.749, 4.778]
    >>> nonlinear_steady_state(car, 20.0, a_y=9.0)
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.errors.NoSteadyStateError: a_y = 9 m/s^2 at v_x = 20 m/s is beyond the limit: ...
    """
    if (delta is None) == (a_y is None):
        raise OperatingPointError("give one of delta [rad] or a_y [m/s^2], not "
                                  f"{'both' if delta is not None else 'neither'}")
    v, a_x, model, law = _setup(vehicle, v_x, a_x, single=False)
    limits, _ = _limits(vehicle, model, law, a_x)
    a_lim = float(np.min(limits))
    if a_y is not None:
        a = _as_array(a_y, "a_y", "m/s^2")
        v_b, a = _broadcast(v, a, "a_y")
        bad = ~(np.abs(a) < a_lim)
        if np.any(bad):
            raise NoSteadyStateError(
                f"a_y = {float(a[bad].flat[0]):.6g} m/s^2 at v_x = "
                f"{float(v_b[bad].flat[0]):.6g} m/s is beyond the limit: the largest "
                f"steady-state |a_y| is {a_lim:.6g} m/s^2, where the "
                f"{_AXLE_WORDS[_limit_axle(limits)]} reaches its peak force")
        return _states(vehicle, model, law, a_x, _speed_of(v, v_b), a)
    d = _as_array(delta, "delta", "rad")
    v_b, d = _broadcast(v, d, "delta")
    if v_b.size:
        _critical_check(vehicle, float(np.max(v_b)), a_x)
    if not math.isfinite(a_lim):
        _, _, ug0 = _branch(vehicle, model, law, a_x, 0.0)
        return _states(vehicle, model, law, a_x, _speed_of(v, v_b),
                       d / (vehicle.wheelbase / v_b**2 + float(ug0)))
    if v_b.size and not np.any(d):  # straight driving, a_y = 0: no limit to solve for
        return _states(vehicle, model, law, a_x, _speed_of(v, v_b), np.zeros(d.shape))
    a_top, d_top = _steer_limits(vehicle, model, law, a_x, v_b, a_lim)
    bad = ~(np.abs(d) <= d_top)
    if np.any(bad):
        i = np.unravel_index(int(np.argmax(bad)), bad.shape)
        top_a, top_d, speed = float(a_top[i]), float(d_top[i]), float(v_b[i])
        where = (f"at the limit a_y = {a_lim:.6g} m/s^2" if top_a == a_lim else
                 f"at a_y = {top_a:.6g} m/s^2, where the steady state turns unstable (the "
                 f"limit is {a_lim:.6g} m/s^2)")
        raise NoSteadyStateError(
            f"delta = {float(d[i]):.6g} rad at v_x = {speed:.6g} m/s is beyond the "
            f"limit: the largest steer with a steady state is {top_d:.6g} rad, {where}")
    magnitude = _solve_steer(vehicle, model, law, a_x, v_b, np.abs(d), a_top, d_top, a_lim)
    return _states(vehicle, model, law, a_x, _speed_of(v, v_b), np.sign(d) * magnitude)


def nonlinear_steady_turn_banked(vehicle: Vehicle, v_x: float, kappa: float, phi: float,
                                 a_x: float = 0.0) -> tuple[float, float, float]:
    r"""The steady turn of the nonlinear model on a path of curvature kappa, on a rolled road.

    At :math:`r = v_x\kappa` the tires carry :math:`a_{y} = v_x^2\kappa +
    g\sin\phi` (the lateral acceleration relative to the road plane, eq. 1.12
    with :math:`-m g\sin\phi`, :func:`nonlinear_rhs`'s ``phi``), split
    between the axles by the moment balance as on a flat road: the slips are
    those of :func:`nonlinear_steady_state` at that :math:`a_y`, and the
    kinematics of eqs. (1.2), (1.6) give :math:`v_y = v_x\alpha_2 + a_2 r`
    and :math:`\delta = l\kappa + \alpha_2 - \alpha_1`. The tire loads
    are the flat road's (as :func:`nonlinear_rhs`).

    Parameters
    ----------
    vehicle : Vehicle
        The car, with its tire law.
    v_x : float
        Forward speed [m/s].
    kappa : float
        Path curvature [1/m].
    phi : float
        Road roll [rad], positive where the road falls to the right.
    a_x : float
        Longitudinal acceleration of the loads [m/s^2] (default 0).

    Returns
    -------
    (v_y, r, delta) : tuple of float
        [m/s], [rad/s], [rad].

    Raises
    ------
    NoSteadyStateError
        Where the tires' :math:`|a_y|` is at or beyond the limit.

    Examples
    --------
    >>> import math
    >>> from lazyveh_ctrl import Vehicle
    >>> from lazyveh_ctrl.tires import Tire
    >>> car = Vehicle.from_preset("chapter").replace(tire=Tire("fiala", mu=0.9))
    >>> v_y, r, delta = nonlinear_steady_turn_banked(car, 20.0, 0.01, math.asin(-4.0 / 9.81))
    >>> round(r, 12), round(delta - car.wheelbase * 0.01, 12)  # no tire force: kinematic
    (0.2, 0.0)
    """
    v, k, roll = (float(q) for q in (v_x, kappa, phi))
    a_tire = v * v * k + GRAVITY * math.sin(roll)
    ss = nonlinear_steady_state(vehicle, v, a_y=a_tire, a_x=a_x)
    alpha = np.asarray(ss.alpha, dtype=float)
    r = v * k
    a2 = float(vehicle.params[2])
    return (v * float(alpha[1]) + a2 * r, r,
            vehicle.wheelbase * k + float(alpha[1]) - float(alpha[0]))


def _broadcast(v, values, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Speeds and steers (or a_y) broadcast to one shape, or OperatingPointError."""
    try:
        v_b, out = np.broadcast_arrays(np.asarray(v, dtype=float), values)
    except ValueError:
        raise OperatingPointError(
            f"v_x of shape {np.shape(v)} and {name} of shape {np.shape(values)} must "
            "broadcast to one shape") from None
    return v_b, np.array(out, dtype=float)


def _speed_of(v, v_b):
    """The speed a :class:`NonlinearSteadyState` carries: a float if one was given."""
    return v if isinstance(v, float) else np.array(v_b)


# -- the handling diagram -------------------------------------------------------------------

_AXLE_WORDS = {"front": "front axle", "rear": "rear axle", "both": "front and rear axle each"}


def _limit_axle(limits) -> str:
    """Which axle limits a_y: 'front', 'rear' or 'both' (within a relative 1e-9)."""
    front, rear = limits
    if abs(front - rear) <= _BEHAVIOUR_RTOL * min(front, rear):
        return "both"
    return "front" if front < rear else "rear"


@dataclasses.dataclass(frozen=True)
class HandlingDiagram:
    r"""The handling diagram of a vehicle (see :func:`handling_diagram`).

    Attributes
    ----------
    vehicle : Vehicle
    v_x : float
        Forward speed of ``delta`` [m/s].
    a_x : float
        Longitudinal acceleration of the loads [m/s^2].
    a_y : ndarray
        Steady-state lateral acceleration [m/s^2], the abscissa.
    delta : ndarray
        Steady-state steer angle at ``v_x`` [rad].
    delta_minus_l_kappa : ndarray
        :math:`\delta - l\kappa = |\alpha_1| - |\alpha_2|` [rad], the same at
        every speed.
    understeer_gradient : ndarray
        :math:`d(\delta - l\kappa)/da_y` [rad/(m/s^2)]; :math:`K l` at small
        :math:`a_y` (eq. 1.31), positive when understeering.
    stable : ndarray of bool
        Whether the steady state at ``v_x`` is stable: both ``eigenvalues``
        in the open left half plane.
    eigenvalues : ndarray of complex, shape (n, 2)
        Eigenvalues [1/s] of the lateral dynamics linearised at each steady
        state (:attr:`NonlinearSteadyState.A`, the local tire slopes), the
        larger real part first.
    a_y_limit : float
        The largest steady-state :math:`|a_y|` [m/s^2], where the first axle
        reaches its peak force; inf for the linear law.
    limit_axle : str
        ``'front'``, ``'rear'``, ``'both'`` (they peak at the same
        :math:`a_y`) or ``'none'`` (the linear law).
    limit_behaviour : str
        ``'understeer'`` if the front axle saturates first, ``'oversteer'``
        if the rear does. When both peak at the same :math:`a_y` (equal
        friction and static loads, the usual case) the axle that needs the
        larger slip angle there counts as first: :math:`\delta - l\kappa >
        0` at the limit is understeer. For the linear law, the sign of
        :math:`K`. ``'neutral'`` only for an exact balance.
    delta_minus_l_kappa_at_limit : float
        :math:`|\alpha_{1}| - |\alpha_{2}|` at :math:`a_{y,lim}` [rad] (nan
        for the linear law).
    delta_max : float
        The largest steer with a steady state at ``v_x`` [rad]: at the
        limit, or at the fold where an oversteering car's steady state turns
        unstable; inf for the linear law. At, above or within
        :data:`lazyveh_ctrl.plant.CRITICAL_MARGIN` of the small-slip critical
        speed it is 0: the steady state is unstable from straight driving on
        (the fold is at :math:`a_y = 0`, where it tends as :math:`v_x \to
        v_c`), and no steer has a steady state
        (:func:`nonlinear_steady_state` raises ``CriticalSpeedError``).
    a_y_at_delta_max : float
        The lateral acceleration there [m/s^2] (0 at or above the critical
        speed).
    """

    vehicle: Vehicle
    v_x: float
    a_x: float
    a_y: np.ndarray
    delta: np.ndarray
    delta_minus_l_kappa: np.ndarray
    understeer_gradient: np.ndarray
    stable: np.ndarray
    eigenvalues: np.ndarray
    a_y_limit: float
    limit_axle: str
    limit_behaviour: str
    delta_minus_l_kappa_at_limit: float
    delta_max: float
    a_y_at_delta_max: float

    def to_dict(self) -> dict:
        """Plain numbers for JSON (SI units; inf and nan become None)."""
        return {
            "vehicle": self.vehicle.name, "tire": self.vehicle.tire.model, "v_x": self.v_x,
            "a_x": self.a_x, "a_y": finite_or_none(self.a_y),
            "delta": finite_or_none(self.delta),
            "delta_minus_l_kappa": finite_or_none(self.delta_minus_l_kappa),
            "understeer_gradient": finite_or_none(self.understeer_gradient),
            "stable": [bool(s) for s in self.stable],
            "eigenvalues_real": finite_or_none(self.eigenvalues.real),
            "eigenvalues_imag": finite_or_none(self.eigenvalues.imag),
            "a_y_limit": finite_or_none(self.a_y_limit), "limit_axle": self.limit_axle,
            "limit_behaviour": self.limit_behaviour,
            "delta_minus_l_kappa_at_limit": finite_or_none(self.delta_minus_l_kappa_at_limit),
            "delta_max": finite_or_none(self.delta_max),
            "a_y_at_delta_max": finite_or_none(self.a_y_at_delta_max),
            "units": {"v_x": "m/s", "a_x": "m/s^2", "a_y": "m/s^2", "delta": "rad",
                      "delta_minus_l_kappa": "rad", "understeer_gradient": "rad/(m/s^2)",
                      "eigenvalues_real": "1/s", "eigenvalues_imag": "1/s",
                      "a_y_limit": "m/s^2", "delta_minus_l_kappa_at_limit": "rad",
                      "delta_max": "rad", "a_y_at_delta_max": "m/s^2"},
        }

    def __repr__(self) -> str:
        return short_repr(self, "vehicle", "v_x", "a_y_limit", "limit_axle", "limit_behaviour",
                          "delta_max", "a_y_at_delta_max")

    def plot(self, ax=None, **kw):
        """Draw the handling diagram (:func:`lazyveh_ctrl.plotting.plot_handling_diagram`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes or array of Axes, optional
            Axes to draw in; default a new figure.
        **kw
            Passed to :func:`~lazyveh_ctrl.plotting.plot_handling_diagram`.

        Returns
        -------
        lazyveh_ctrl.plotting.base.PlotResult
            A ``ct.ControlPlot``.
        """
        from .plotting.handling import plot_handling_diagram  # matplotlib only when drawing

        return plot_handling_diagram(self, ax=ax, **kw)


def handling_diagram(vehicle: Vehicle, v_x, *, a_y=None, n: int = 101,
                     a_x=0.0) -> HandlingDiagram:
    r"""The handling diagram: steer and understeer gradient against lateral acceleration.

    Parameters
    ----------
    vehicle : Vehicle
        The car, with its tire law.
    v_x : float
        Forward speed [m/s] for the steer angle ``delta`` (the rest of the
        diagram does not depend on it).
    a_y : array_like, optional
        Lateral accelerations [m/s^2], each :math:`|a_y| < a_{y,lim}`.
        Default ``n`` points from 0 to 0.999 :math:`a_{y,lim}`, or to the
        chapter's 0.5 g for the linear law (which has no limit).
    n : int
        Number of default points (>= 2).
    a_x : float
        Longitudinal acceleration of the loads [m/s^2] (needs ``cg_height``).

    Returns
    -------
    HandlingDiagram

    Raises
    ------
    NoSteadyStateError
        An ``a_y`` at or beyond the limit.
    OperatingPointError
        A bad speed, ``a_y`` (also empty), ``a_x`` or ``n``.
    ResultSizeError
        More points (``n`` or ``a_y``) than fit the package's memory limit
        (:func:`lazyveh_ctrl.errors.check_memory`; about 3.4 million).

    Notes
    -----
    From the steady state (module docstring): :math:`\delta - l\kappa =
    |\alpha_1| - |\alpha_2|` and, with the local tire slopes :math:`k_i =
    -\partial F_{yi}/\partial\alpha_i`,

    .. math::

        \frac{d(\delta - l\kappa)}{da_y} = \frac{m a_2}{l k_1}
        - \frac{m a_1}{l k_2} \;\to\; \frac{m}{l}\left(\frac{a_2}{C_{\alpha 1}}
        - \frac{a_1}{C_{\alpha 2}}\right) = K l \quad (a_y \to 0),

    the chapter's stability factor (1.31) times the wheelbase: the linear
    steady state :math:`\delta = l\kappa(1 + K v_x^2)` of (1.40) with
    :math:`a_y = v_x^2\kappa` is :math:`\delta - l\kappa = K l\,a_y`.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle
    >>> from lazyveh_ctrl.tires import Tire
    >>> car = Vehicle.from_preset("chapter").replace(tire=Tire("fiala", mu=0.9))
    >>> hd = handling_diagram(car, 20.0)
    >>> round(hd.a_y_limit, 6), hd.limit_behaviour   # mu g
    (8.829, 'understeer')
    >>> round(float(hd.understeer_gradient[0] / (car.stability_factor * car.wheelbase)), 12)
    1.0
    """
    v, a_x, model, law = _setup(vehicle, v_x, a_x)
    limits, _ = _limits(vehicle, model, law, a_x)
    a_lim = float(np.min(limits))
    if a_y is None:
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
            raise OperatingPointError(f"n must be an integer >= 2 (points), got {n!r}")
        _check_diagram_size("n", int(n))
        top = LINEAR_TIRE_A_Y if not math.isfinite(a_lim) else 0.999 * a_lim
        grid = np.linspace(0.0, top, int(n))
    else:
        grid = np.atleast_1d(_as_array(a_y, "a_y", "m/s^2"))
        if grid.ndim != 1 or grid.size == 0:
            raise OperatingPointError(f"a_y must be 1-D with at least one value [m/s^2], got "
                                      f"shape {grid.shape}", argument="a_y")
        _check_diagram_size("a_y", grid.size)
    ss = nonlinear_steady_state(vehicle, v, a_y=grid, a_x=a_x)
    _, _, gradient = _branch(vehicle, model, law, a_x, np.abs(grid))
    slips = np.abs(ss.alpha)
    if math.isfinite(a_lim):
        front, rear = _branch(vehicle, model, law, a_x, a_lim)[0]
        at_limit = float(front - rear)
        axle = _limit_axle(limits)
        behaviour = {"front": "understeer", "rear": "oversteer"}.get(axle) or _sign_word(
            at_limit, float(front + rear))
    else:
        axle, at_limit = "none", math.nan
        p = vehicle.params.copy()
        p[4:6] = axle_stiffness(p, a_x, vehicle.tire.cg_height)
        m, a1, a2, _, c1, c2 = p
        ell = a1 + a2
        behaviour = _sign_word(m / ell * (a2 / c1 - a1 / c2), m / ell * (a2 / c1 + a1 / c2))
    try:
        _critical_check(vehicle, v, a_x)
        a_top, d_top = _steer_limit(vehicle, model, law, a_x, v, a_lim)
    except CriticalSpeedError:  # unstable from a_y = 0 on: the fold is there
        a_top = d_top = 0.0
    eigenvalues = np.sort_complex(np.linalg.eigvals(ss.A))[..., ::-1]
    return HandlingDiagram(
        vehicle=vehicle, v_x=v, a_x=a_x, a_y=grid, delta=np.asarray(ss.delta),
        delta_minus_l_kappa=np.sign(grid) * (slips[..., 0] - slips[..., 1]),
        understeer_gradient=gradient, stable=np.asarray(ss.stable),
        eigenvalues=eigenvalues, a_y_limit=a_lim,
        limit_axle=axle, limit_behaviour=behaviour, delta_minus_l_kappa_at_limit=at_limit,
        delta_max=d_top, a_y_at_delta_max=a_top)


#: Peak working memory of the handling diagram per point [bytes] (measured: about 292).
_DIAGRAM_POINT_BYTES = 320


def _check_diagram_size(name: str, points: int) -> None:
    """ResultSizeError before allocating a diagram above the memory limit (the one rule)."""
    check_memory("the handling diagram", points * _DIAGRAM_POINT_BYTES,
                 f"{points:,} points x about {_DIAGRAM_POINT_BYTES} B of working memory",
                 hint=f"give {name} at most {MAX_BYTES // _DIAGRAM_POINT_BYTES:,} points")


def _sign_word(value: float, scale: float) -> str:
    """'understeer' (> 0), 'oversteer' (< 0) or 'neutral' within a relative 1e-9 of scale."""
    if abs(value) <= _BEHAVIOUR_RTOL * abs(scale):
        return "neutral"
    return "understeer" if value > 0 else "oversteer"
