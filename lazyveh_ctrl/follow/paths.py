"""Step 2 of a road-following run: the four ways to simulate plants on a :class:`RunSetup`.

Each path takes the setup, the plants and their parameters (shape (n, 6))
and returns the states ``(v_y, r, X, Y, psi)``, shape (n, 5, n_t), and the
applied steer, shape (n, n_t):

* :func:`run_open_loop`: the feed-forward alone through :func:`lazyveh_ctrl.simulate`;
* :func:`run_kernel`: the closed-loop RK4 kernel of :mod:`lazyveh_ctrl.core.closedloop`
  (``engine='fast'``, every closed loop and every run along a speed profile);
* :func:`run_control`: :func:`control.input_output_response` on
  :func:`lazyveh_ctrl.steering.closed_loop_system` (``engine='control'``);
* :func:`run_saturating`: plants with a saturating tire, the kernel with the
  tire law in place of eq. (1.14).

:func:`open_loop_kernel` is the kernel of an open loop at a constant speed
(zero feedback gain): the saturating plants' open loop, and the metrics-only
mode of an open-loop :func:`lazyveh_ctrl.sweep`.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from .. import steering
from ..core import closedloop
from ..core.conventions import PATH_STATES
from ..errors import check_option
from ..maneuvers import Maneuver
from ..plant import vehicle_params
from ..simulation import is_saturating, simulate
from .setup import RunSetup

__all__ = ["TirePlant", "open_loop_kernel", "run_control", "run_kernel", "run_open_loop",
           "run_saturating", "saturating_initial_errors", "saturating_kernel",
           "saturating_metrics"]


def run_open_loop(setup: RunSetup, plants, batch: bool, params):
    """The feed-forward alone, through :func:`lazyveh_ctrl.simulate` (``setup.options.engine``)."""
    t, opts = setup.timepts, setup.options
    x0 = setup.initial_states(params)
    vx = setup.v_x_samples
    delta = setup.feedforward.delta
    name = f"road {setup.road.name or '(unnamed)'}"  # a divergence's label names the road
    maneuver = ([Maneuver(t, vx, delta, x0=x, name=name) for x in x0] if batch
                else Maneuver(t, vx, delta, x0=x0[0], name=name))
    # only the states: the outputs are computed once, from them, in the metrics step
    resp = simulate(plants if batch else plants[0], maneuver, timepts=t, engine=opts.engine,
                    solve_ivp_kwargs=opts.solve_ivp_kwargs, outputs=list(PATH_STATES))
    y = np.asarray(resp.y)  # (state, trace, time) for a batch
    states = np.moveaxis(y, 1, 0) if batch else y[None]
    return states, np.broadcast_to(delta, (len(plants), t.size))


def run_control(setup: RunSetup, plants, params):
    """The closed loop on :func:`control.input_output_response`, one plant at a time."""
    t = setup.timepts
    kwargs = dict(setup.options.solve_ivp_kwargs or {"rtol": 1e-10, "atol": 1e-10})
    method = kwargs.pop("method", "DOP853")
    # one interconnection; each plant enters as python-control params
    act = setup.options.actuator if setup.options.actuator is not None else plants[0].actuator
    cl = steering.closed_loop_system(setup.vehicle, setup.road, design=setup.design,
                                     actuator=act)
    u = np.vstack([setup.v_x_samples, setup.feedforward.delta, setup.error_ref])
    # the actuator at rest at the first feed-forward steer (its linear part's steady state)
    rest = _actuator_rest(act, float(setup.feedforward.command_before([-1e9])[0]))
    states, steer = [], []
    for p, x in zip(plants, setup.initial_states(params), strict=True):
        # the plant's states, then the reference point's arc length (road_errors.s_ref)
        resp = ct.input_output_response(cl, t, u, np.concatenate([x, [0.0], rest]),
                                        params=vehicle_params(p),
                                        solve_ivp_method=method, solve_ivp_kwargs=kwargs)
        if not resp.success:
            raise RuntimeError(f"python-control integration failed: {resp.message}")
        states.append(np.asarray(resp.states)[:5])
        steer.append(np.asarray(resp.outputs["delta"]))
    return np.array(states), np.array(steer)


def _actuator_rest(act, delta0: float) -> np.ndarray:
    """The states of the python-control actuator at rest at the steer ``delta0`` [rad]."""
    from ..actuator import linear_system

    if act.ideal:
        return np.zeros(0)
    lin = linear_system(act.without_limits())
    return -np.linalg.solve(lin.A, lin.B[:, 0] * delta0) if lin.nstates else np.zeros(0)


def open_loop_kernel(setup: RunSetup, params) -> closedloop.ClosedLoopSetup:
    """The kernel of an open loop at a constant speed: the feed-forward, zero feedback gain.

    The closed-loop kernel of :mod:`lazyveh_ctrl.core.closedloop` with
    :math:`K = 0`: the plants under ``setup.feedforward.delta`` (linear
    between the samples, as :func:`run_open_loop` holds it), eqs. (1.14),
    (1.52)-(1.54) in the reference point's frame. The substeps are those the
    plants' fastest poles need (:func:`~lazyveh_ctrl.core.closedloop.stable_substeps`),
    at least ``setup.options.substeps``. Its trajectories are
    :func:`run_open_loop`'s up to RK4's truncation error (1e-10 m on chapter
    road 2 at the default grid, ``tests/test_robustness.py``).

    Parameters
    ----------
    setup : RunSetup
        An open-loop run at a constant speed (``setup.kernel`` is None).
    params : array_like, shape (n, 6)
        Every plant the kernel will run (they set the substeps).

    Returns
    -------
    lazyveh_ctrl.core.closedloop.ClosedLoopSetup
    """
    return closedloop.closed_loop_setup(
        setup.road.pieces, setup.v_x, setup.timepts, setup.feedforward.delta,
        substeps=closedloop.stable_substeps(params, setup.v_x, None, setup.timepts,
                                            int(setup.options.substeps)),
        roll=setup.road.roll if setup.road.banked else None)


#: Folded tire laws a :class:`TirePlant` keeps, one per a_x (with load transfer).
_LAWS = 64


class TirePlant:
    r"""Eq. (1.14) with a tire law, for the closed-loop kernel's ``plant_rhs``.

    ``plant(v_y, r, delta, v_x, j) -> (dv_y/dt, dr/dt)`` at stage ``j`` of
    :func:`lazyveh_ctrl.core.closedloop.stage_times`, and
    :meth:`a_y` (eq. 1.10) at an output sample. ``rows`` are the plants'
    parameters, shape (6,) (Python floats in and out) or (n, 6) (arrays of n
    plants, one tire law). The axle loads and stiffnesses are those of
    :func:`lazyveh_ctrl.tires.axle_forces`, one folded law
    (:func:`lazyveh_ctrl.tires.axle_law`) per distinct :math:`a_x`; the slips
    are eqs. (1.2), (1.6) in their small-angle form. One plant runs the same
    IEEE operations as a batch, on arrays of one plant.

    Parameters
    ----------
    tire : Tire
        The law of every plant.
    rows : ndarray, shape (6,) or (n, 6)
        The plants' parameters.
    a_x : sequence of float
        Longitudinal acceleration at every stage [m/s^2] (the loads).
    a_x_samples : sequence of float, optional
        ... and at every output sample, for :meth:`a_y` (default 0).
    """

    def __init__(self, tire, rows, a_x, a_x_samples=None):
        from .. import tires

        rows = np.asarray(rows, dtype=float)
        self.one = one = rows.ndim == 1
        self.m, self.a1, self.a2, self.iz = (
            (float(q) for q in rows[:4]) if one else
            (np.ascontiguousarray(rows[:, k]) for k in range(4)))
        shape_c = None if tire.shape_c is None else np.asarray(tire.shape_c, dtype=float)
        shape_e = None if tire.shape_e is None else np.asarray(tire.shape_e, dtype=float)

        def law(ax):
            # the two axles as rows: shape (2,) for one plant, (2, n) for a batch
            loads = tires.axle_loads(rows, ax, tire.cg_height).T
            stiffness = tires.axle_stiffness(rows, ax, tire.cg_height).T
            c = None if shape_c is None else shape_c.reshape((2,) + (1,) * (loads.ndim - 1))
            e = None if shape_e is None else shape_e.reshape((2,) + (1,) * (loads.ndim - 1))
            return tires.axle_law(tire.model, np.ascontiguousarray(loads), tire.mu,
                                  np.ascontiguousarray(stiffness), c, e)

        self.a_x = list(a_x)
        self.a_x_samples = None if a_x_samples is None else list(a_x_samples)
        # without a CG height the loads, and so the law, do not depend on a_x; with one, a
        # law per a_x met, at most _LAWS kept (a profile's a_x can take a value per stage)
        self.make_law = law
        self.fixed = law(0.0) if tire.cg_height is None else None
        self.laws: dict = {}
        self.alpha = np.empty((2,) if one else (2, rows.shape[0]))

    def law(self, ax):
        """The folded law of both axles at the loads of ``a_x = ax``."""
        if self.fixed is not None:
            return self.fixed
        hit = self.laws.get(ax)
        if hit is None:
            if len(self.laws) >= _LAWS:
                self.laws.clear()
            self.laws[ax] = hit = self.make_law(ax)
        return hit

    def forces(self, v_y, r, delta, v_x, ax):
        """The axle forces ``(F_y1, F_y2)`` [N] at the loads of ``a_x = ax``."""
        alpha = self.alpha
        alpha[0] = (v_y + self.a1 * r) / v_x - delta
        alpha[1] = (v_y - self.a2 * r) / v_x
        f = self.law(ax)(alpha)
        return f.tolist() if self.one else (f[0], f[1])

    def __call__(self, v_y, r, delta, v_x, j):
        r""":math:`(\dot v_y, \dot r)` at stage ``j`` (eq. 1.14 with the tire's forces)."""
        f1, f2 = self.forces(v_y, r, delta, v_x, self.a_x[j])
        return (f1 + f2) / self.m - r * v_x, (self.a1 * f1 - self.a2 * f2) / self.iz

    def a_y(self, v_y, r, delta, v_x, n):
        """:math:`a_y = (F_{y1} + F_{y2})/m` [m/s^2] at output sample ``n`` (eq. 1.10)."""
        ax = 0.0 if self.a_x_samples is None else self.a_x_samples[n]
        f1, f2 = self.forces(v_y, r, delta, v_x, ax)
        return (f1 + f2) / self.m


def _stage_a_x(setup: RunSetup, kernel) -> list:
    """a_x at every stage of the kernel's grid [m/s^2] (the loads); 0 at a constant speed."""
    tf = closedloop.stage_times(setup.timepts, kernel.substeps)
    if setup.profile is None:
        return [0.0] * tf.size
    prof = setup.profile
    s_f = np.minimum(prof.arc_length(tf), setup.road.length)
    return np.asarray(prof.acceleration(s_f), dtype=float).tolist()


def saturating_initial_errors(setup: RunSetup, plants, params, a_x0: float) -> np.ndarray:
    r""":meth:`RunSetup.initial_errors`, each saturating plant in its own steady turn at kappa(0).

    The steady turn of the nonlinear model (:func:`lazyveh_ctrl.nonlinear_steady_state`)
    at :math:`a_y = v_x^2\kappa(0)`, with the course along the road if
    ``initial_heading`` is ``'course'``; on a banked road the steady turn on the
    rolled road (:func:`lazyveh_ctrl.nonlinear.nonlinear_steady_turn_banked`, the
    tires' :math:`a_y = v_x^2\kappa(0) + g\sin\phi(0)`); on a road that starts
    straight and flat, the initial errors of the linear plant (zero).
    """
    from ..nonlinear import nonlinear_steady_state, nonlinear_steady_turn_banked

    k0 = float(setup.road.curvature(0.0))
    phi0 = float(setup.road.roll(0.0)) if setup.road.banked else 0.0
    x0 = setup.initial_errors(params)
    for i, p in enumerate(plants):
        if is_saturating(p) and phi0 != 0.0:
            x0[i, 0], x0[i, 1], _ = nonlinear_steady_turn_banked(p, setup.v_x, k0, phi0, a_x0)
            if setup.options.initial_heading == "course":
                x0[i, 3] = -math.atan2(x0[i, 0], setup.v_x)
        elif is_saturating(p) and k0 != 0.0:
            ss = nonlinear_steady_state(p, setup.v_x, a_y=setup.v_x**2 * k0, a_x=a_x0)
            x0[i, 0], x0[i, 1] = float(ss.v_y), float(ss.r)
            if setup.options.initial_heading == "course":
                x0[i, 3] = -math.atan2(x0[i, 0], setup.v_x)
    return x0


def saturating_kernel(setup: RunSetup, params) -> closedloop.ClosedLoopSetup:
    """The kernel saturating plants run on: the run's own, or :func:`open_loop_kernel`.

    Refuses an engine other than ``'fast'`` (OptionError).
    """
    check_option("engine with a saturating-tire plant", setup.options.engine, ("fast",))
    return setup.kernel if setup.kernel is not None else open_loop_kernel(setup, params)


def run_saturating(setup: RunSetup, plants, params):
    """Plants with a saturating tire: the kernel with the tire law for eq. (1.14).

    The plants of one tire law run as one batch.
    """
    kernel = saturating_kernel(setup, params)
    a_x = _stage_a_x(setup, kernel)
    x0 = saturating_initial_errors(setup, plants, params, a_x[0])
    n_t = setup.timepts.size
    states, steer = np.empty((len(plants), 5, n_t)), np.empty((len(plants), n_t))
    groups: dict = {}
    for i, p in enumerate(plants):
        groups.setdefault(p.tire, []).append(i)
    for tire, idx in groups.items():
        rows = params[idx] if len(idx) > 1 else params[idx[0]]
        # linear-tire plants of a mixed batch: eq. (1.14) itself, as they run alone
        rhs = TirePlant(tire, rows, a_x) if is_saturating(plants[idx[0]]) else None
        x, d = closedloop.simulate_closed_loop(kernel, rows, x0[idx], plant_rhs=rhs)
        states[idx], steer[idx] = x, d
    return states, steer


def saturating_metrics(setup: RunSetup, kernel, plants, params) -> closedloop.FollowMetrics:
    """The metrics-only mode of the kernel for plants of one saturating tire law.

    :func:`lazyveh_ctrl.core.closedloop.closed_loop_metrics` with the tire law
    (:class:`TirePlant`) for eq. (1.14) and its :math:`a_y` for eq. (1.69); the
    initial states of :func:`run_saturating`, so the metrics are those of
    :func:`run_saturating` and :func:`~lazyveh_ctrl.follow.result.measure` to
    round-off.

    Parameters
    ----------
    setup : RunSetup
        The prepared run.
    kernel : lazyveh_ctrl.core.closedloop.ClosedLoopSetup
        :func:`saturating_kernel` (built once for every chunk of a sweep).
    plants : sequence of Vehicle
        The plants, all with one saturating tire.
    params : ndarray, shape (n, 6)
        Their parameters.

    Returns
    -------
    lazyveh_ctrl.core.closedloop.FollowMetrics
    """
    a_x = _stage_a_x(setup, kernel)
    x0 = saturating_initial_errors(setup, plants, params, a_x[0])
    ax_samples = (None if setup.profile is None else
                  np.broadcast_to(setup.feedforward.a_x, setup.timepts.shape).tolist())
    plant = TirePlant(plants[0].tire, np.atleast_2d(params), a_x, ax_samples)
    return closedloop.closed_loop_metrics(kernel, params, x0, plant_rhs=plant,
                                          plant_a_y=plant.a_y)


def run_kernel(setup: RunSetup, plants, params):
    """The closed loop on the fast RK4 kernel, the plants as one batch."""
    return closedloop.simulate_closed_loop(setup.kernel, params, setup.initial_errors(params))
