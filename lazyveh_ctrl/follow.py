r"""Road following: feed-forward laws, feedback and a mismatched plant.

:func:`follow_road` checks the road first
(:func:`lazyveh_ctrl.feasibility.check_feasibility`), then drives a plant
along the road with one of the laws of :mod:`lazyveh_ctrl.steering`,
optionally with LQR feedback on the path errors, and measures how far it
leaves the road.

Conventions
-----------
* The speed :math:`v_x` is constant and the reference point is at
  :math:`s = v_x t` (as in the chapter); the run lasts ``road.length / v_x``.
* The car starts on the road, at the start point, in the plant's steady
  state of the initial road curvature :math:`\kappa_0` (:math:`r = v_x
  \kappa_0`, :math:`v_y = (S_y/S_\kappa)\kappa_0`), heading along the road.
  "Along the road" means by default (``initial_heading="course"``) that the
  velocity of the mass centre is tangent to the road, so the body axis is
  rotated by the side slip, :math:`\psi_0 = \theta_0 - \arctan(v_{y0}/v_x)`
  (Fig. 1.26); ``initial_heading="body"`` puts the body axis on the tangent,
  :math:`\psi_0 = \theta_0`, which starts the car with a course error of
  :math:`\beta_0`. On roads that start straight (road 2) both are the same.
* Cross-track error is the signed distance of the mass centre from the
  nearest road point (left positive), searched within 30 m of :math:`s = v_x t`
  (the window of :meth:`lazyveh_ctrl.roads.Road.project`, solved by Newton steps
  from :math:`v_x t`, :func:`lazyveh_ctrl.core.geometry.project_near`); heading error is
  :math:`\psi - \theta` there, which includes the side slip.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import control as ct
import numpy as np

from . import steering
from .core import geometry
from .core.closedloop import simulate_closed_loop
from .core.conventions import ENGINES, FEEDBACKS, PATH_OUTPUTS, PATH_STATES
from .core.model import LINEAR_TIRE_A_Y
from .errors import InfeasibleRoadError
from .feasibility import (
    DELTA_MAX,
    DELTA_RATE_MAX,
    FeasibilityReport,
    _positive,
    check_feasibility,
)
from .maneuvers import Maneuver
from .plant import check_speed, path_outputs
from .roads import Road
from .simulation import simulate
from .vehicle import Vehicle

__all__ = [
    "FollowResult",
    "follow_road",
    "road_timepts",
]

_INITIAL_HEADINGS = ("course", "body")
_S_SOURCES = ("time", "projection")


def road_timepts(road: Road, v_x: float, dt: float = 0.01, shift: float = 0.0) -> np.ndarray:
    r"""Time grid [s] of a run: step about ``dt`` from 0 to ``road.length / v_x``.

    It holds the times :math:`s_j/v_x` of the road joins and, with
    ``shift`` [s] (the preview time), :math:`s_j/v_x - \tau`, so that a
    feed-forward that is linear in time between them is held exactly.
    """
    dt = _positive("dt", dt, "s")
    t_end = road.length / v_x
    n = max(int(math.ceil(t_end / dt - 1e-9)), 1)
    t = np.linspace(0.0, t_end, n + 1)
    kinks = road.joins / v_x
    kinks = np.concatenate([kinks, kinks - shift]) if shift else kinks
    t = np.union1d(t, kinks[(kinks > 0) & (kinks < t_end)])
    keep = np.concatenate([np.diff(t) > 1e-9, [True]])
    keep[-1] = True
    t = t[keep]
    t[-1] = t_end
    return t


@dataclasses.dataclass(frozen=True, eq=False)
class FollowResult:
    """Outcome of :func:`follow_road`.

    For a batch of plants the series have a leading trace axis and the
    metrics are arrays, one per plant.

    Attributes
    ----------
    response : control.TimeResponseData
        Signals by name: the plant outputs of :func:`lazyveh_ctrl.path_model`
        (``v_y, r, X, Y, psi, beta, a_y, kappa, x_0, y_0, X_0, Y_0``) and
        ``delta`` [rad], ``cross_track_error`` [m], ``heading_error`` [rad],
        ``s`` [m] (projected arc length), ``s_ref = v_x t`` [m],
        ``kappa_road`` [1/m] at ``s``; input ``delta``.
    time : ndarray
        [s].
    cross_track_error, heading_error, delta : ndarray
        [m], [rad], [rad].
    s : ndarray
        Projected arc length [m].
    max_cross_track_error, rms_cross_track_error : float or ndarray
        Max of ``|error|`` and its time-weighted RMS [m].
    final_heading_error : float or ndarray
        Heading error at the end [rad].
    max_steer, max_steer_rate : float or ndarray
        Max ``|delta|`` [rad] and ``|d delta/dt|`` [rad/s] of the applied
        (linearly held) steer.
    max_lateral_acceleration : float or ndarray
        Max ``|a_y|`` [m/s^2].
    icr_path : (ndarray, ndarray)
        Global ICR ``(X_0, Y_0)`` [m] (inf on straights), eqs. (1.48)-(1.49).
    road_centers : (ndarray, ndarray)
        Road centres of curvature at ``s_ref`` [m] (nan on straights), eq. (1.99).
    feasibility : FeasibilityReport
    feedforward : lazyveh_ctrl.steering.FeedForward
    gain : ndarray or None
        LQR gain at ``v_x`` (:data:`lazyveh_ctrl.steering.ERROR_STATES` order).
    """

    vehicle: Vehicle
    plant: Vehicle | list
    road: Road
    v_x: float
    law: str
    feedback: str | None
    engine: str
    response: ct.TimeResponseData
    time: np.ndarray
    cross_track_error: np.ndarray
    heading_error: np.ndarray
    delta: np.ndarray
    s: np.ndarray
    max_cross_track_error: float | np.ndarray
    rms_cross_track_error: float | np.ndarray
    final_heading_error: float | np.ndarray
    max_steer: float | np.ndarray
    max_steer_rate: float | np.ndarray
    max_lateral_acceleration: float | np.ndarray
    icr_path: tuple
    road_centers: tuple
    feasibility: FeasibilityReport
    feedforward: steering.FeedForward
    gain: np.ndarray | None = None

    def to_dict(self) -> dict:
        """JSON-ready summary in SI units (metrics and settings, no series)."""

        def num(x):
            a = np.asarray(x, dtype=float)
            return float(a) if a.ndim == 0 else a.tolist()

        return {
            "road": self.road.name, "vehicle": self.vehicle.name,
            "plant": self.plant.name if isinstance(self.plant, Vehicle)
            else [p.name for p in self.plant],
            "v_x": self.v_x, "law": self.law, "feedback": self.feedback or "none",
            "engine": self.engine,
            "max_cross_track_error": num(self.max_cross_track_error),
            "rms_cross_track_error": num(self.rms_cross_track_error),
            "final_heading_error": num(self.final_heading_error),
            "max_steer": num(self.max_steer), "max_steer_rate": num(self.max_steer_rate),
            "max_lateral_acceleration": num(self.max_lateral_acceleration),
            "preview_time": self.feedforward.preview_time,
            "gain": None if self.gain is None else self.gain.tolist(),
            "feasible": self.feasibility.feasible, "warnings": list(self.feasibility.warnings),
        }  # fmt: skip


def _initial_states(plants, road: Road, v: float, heading: str) -> np.ndarray:
    k0 = float(road.curvature(0.0))
    x0, y0 = road.position(0.0)
    th0 = float(road.heading(0.0))
    out = []
    for p in plants:
        v_y, r = steering.steady_state_of_curvature(p, v, k0)
        psi = th0 - math.atan2(v_y, v) if heading == "course" else th0
        out.append([v_y, r, float(x0), float(y0), psi])
    return np.array(out)


def _run_control(vehicle, road, plants, design, t, v, ff, eref, x0, steer_of_s, kwargs):
    if steer_of_s is not None:
        raise ValueError("engine='control' supports s_source='time' only, got 'projection'")
    states, steer = [], []
    for p, x in zip(plants, x0, strict=True):
        cl = steering.closed_loop_system(vehicle, road, plant=p, design=design)
        u = np.vstack([np.full(t.size, v), ff.delta, eref])
        resp = ct.input_output_response(cl, t, u, x, solve_ivp_method=kwargs.get(
            "method", "DOP853"), solve_ivp_kwargs={k: w for k, w in kwargs.items()
                                                  if k != "method"})
        if not resp.success:
            raise RuntimeError(f"python-control integration failed: {resp.message}")
        states.append(resp.states)
        steer.append(resp.outputs[6])
    return np.array(states), np.array(steer)


def follow_road(vehicle: Vehicle, road: Road, v_x, law: str = "static",
                feedback: str | None = None, plant: Vehicle | Sequence[Vehicle] | None = None,
                engine: str = "fast", check: bool = True, *, dt: float = 0.01,
                lag: str = "path", s_source: str = "time", initial_heading: str = "course",
                design: steering.LQRDesign | None = None, limits: dict | None = None,
                a_y_max: float = LINEAR_TIRE_A_Y, delta_max: float = DELTA_MAX,
                delta_rate_max: float = DELTA_RATE_MAX, substeps: int = 2,
                solve_ivp_kwargs: dict | None = None) -> FollowResult:
    r"""Drive a plant along a road at constant speed with a steering law.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model: the feed-forward and the LQR gains use it.
    road : Road
        The road.
    v_x : float
        Constant speed [m/s].
    law : {'static', 'preview', 'inverse'}
        Feed-forward law (:mod:`lazyveh_ctrl.steering`); ``'static'`` is the
        chapter's :math:`\delta = \kappa(s)/S_\kappa(v_x)`.
    feedback : {None, 'lqr'}
        Add gain-scheduled LQR feedback on the path errors.
    plant : Vehicle or sequence of Vehicle, optional
        The simulated car(s); default ``vehicle``. A sequence runs as one
        vectorised batch.
    engine : {'fast', 'control', 'scipy'}
        Open loop: the engine of :func:`lazyveh_ctrl.simulate`. Closed loop
        (``feedback='lqr'`` or ``s_source='projection'``): ``'fast'`` is the
        RK4 kernel :func:`lazyveh_ctrl.core.closedloop.simulate_closed_loop`,
        ``'control'`` is :func:`control.input_output_response` on
        :func:`lazyveh_ctrl.steering.closed_loop_system`.
    check : bool
        Refuse infeasible roads and speeds (:func:`check_feasibility` on
        ``vehicle``).
    dt : float
        Output step [s]; join times are added to the grid.
    lag : {'path', 'yaw'}
        Preview lag, see :func:`lazyveh_ctrl.steering.preview_time`.
    s_source : {'time', 'projection'}
        Arc length the static and preview laws read the curvature at:
        :math:`v_x t` (the chapter) or the car's own projected arc length
        (then the law depends on the state and runs closed loop).
    initial_heading : {'course', 'body'}
        See the module docstring.
    design : LQRDesign, optional
        Gain schedule; default :func:`lazyveh_ctrl.steering.lqr_schedule` of
        ``vehicle`` with ``limits``.
    limits : dict, optional
        Bryson limits of the LQR (:func:`lazyveh_ctrl.steering.lqr_gain`).
    a_y_max, delta_max, delta_rate_max : float
        Limits for the feasibility check [m/s^2, rad, rad/s].
    substeps : int
        RK4 steps per output step (closed loop, fast engine).
    solve_ivp_kwargs : dict, optional
        Options of the ``'control'`` and ``'scipy'`` engines (default DOP853,
        ``rtol=1e-10, atol=1e-10`` closed loop).

    Returns
    -------
    FollowResult

    Raises
    ------
    InfeasibleRoadError
        If ``check`` and the road is infeasible at ``v_x`` (message lists the
        reasons).
    ValueError
        Unknown ``law``, ``feedback``, ``engine`` or option.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle, roads
    >>> car = Vehicle.from_preset("chapter")
    >>> res = follow_road(car, roads.chapter_road_2(), 22.0, law="inverse")
    >>> bool(res.max_cross_track_error < 0.05)
    True
    """
    if law not in steering.LAWS:
        raise ValueError(f"law must be one of {', '.join(steering.LAWS)}, got {law!r}")
    if feedback not in FEEDBACKS:
        raise ValueError(f"feedback must be None or 'lqr', got {feedback!r}")
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if s_source not in _S_SOURCES:
        raise ValueError(f"s_source must be one of {', '.join(_S_SOURCES)}, got {s_source!r}")
    if s_source == "projection" and law == "inverse":
        raise ValueError("s_source='projection' applies to the static and preview laws, "
                         "got law='inverse'")
    if initial_heading not in _INITIAL_HEADINGS:
        raise ValueError(f"initial_heading must be one of {', '.join(_INITIAL_HEADINGS)}, "
                         f"got {initial_heading!r}")
    v = check_speed(v_x, single=True)
    batch = plant is not None and not isinstance(plant, Vehicle)
    plants = list(plant) if batch else [plant or vehicle]
    if not plants or not all(isinstance(p, Vehicle) for p in plants):
        raise TypeError("plant must be a Vehicle or a non-empty sequence of Vehicle")
    report = check_feasibility(vehicle, road, v, a_y_max=a_y_max, delta_max=delta_max,
                               delta_rate_max=delta_rate_max)
    if check and not report.feasible:
        raise InfeasibleRoadError(
            f"road {road.name!r} is infeasible at v_x = {v:g} m/s for vehicle "
            f"{vehicle.name or '(unnamed)'}: " + "; ".join(report.warnings)
            + " (pass check=False to simulate anyway)")
    tau = steering.preview_time(vehicle, v, lag) if law == "preview" else 0.0
    t = road_timepts(road, v, dt, tau)
    ff = steering.feedforward(vehicle, road, v, t, law, lag=lag)
    x0 = _initial_states(plants, road, v, initial_heading)
    params = np.array([p.params for p in plants])
    closed = feedback == "lqr" or s_source == "projection"
    gain = None
    if not closed:
        man = Maneuver(t, np.full(t.size, v), ff.delta, name=f"{law} on {road.name}")
        resp = simulate(plants if batch else plants[0],
                        [Maneuver(t, man.v_x, man.delta, x0=x) for x in x0] if batch
                        else Maneuver(t, man.v_x, man.delta, x0=x0[0]),
                        timepts=t, engine=engine, solve_ivp_kwargs=solve_ivp_kwargs)
        # TimeResponseData holds (state, trace, time) for a batch
        states = np.moveaxis(np.asarray(resp.states), 1, 0) if batch \
            else np.asarray(resp.states)[None]
        steer = np.broadcast_to(ff.delta, (len(plants), t.size))
    else:
        if feedback == "lqr":
            design = design or steering.lqr_schedule(vehicle, limits=limits)
            gain = design.gain(v)
        eref = ff.error_reference(vehicle)
        steer_of_s = None
        if s_source == "projection":
            s_knots = np.union1d(np.linspace(0.0, road.length, 2001), road.joins)
            s_knots = np.concatenate([[-1e6], s_knots, [road.length + 1e6]])
            k_knots = np.asarray(road.curvature(np.clip(s_knots + v * ff.preview_time, 0.0,
                                                        road.length)))
            steer_of_s = (s_knots, k_knots / steering.curvature_gain(vehicle, v))
        if engine == "fast":

            def ref(tt):
                smp = road.evaluate(v * tt)
                return smp.x, smp.y, smp.heading, smp.kappa

            states, steer = simulate_closed_loop(
                params, t, v, x0, ref, ff.delta, gain if gain is not None else np.zeros(4),
                eref, steer_of_s=steer_of_s, substeps=substeps)
        elif engine == "control":
            if gain is None:
                raise ValueError("engine='control' runs closed loop with feedback='lqr' only")
            kwargs = dict(solve_ivp_kwargs or {"rtol": 1e-10, "atol": 1e-10})
            states, steer = _run_control(vehicle, road, plants, design, t, v, ff, eref, x0,
                                         steer_of_s, kwargs)
        else:
            raise ValueError("closed loop runs on engine 'fast' or 'control', got 'scipy'")
    return _result(vehicle, plants, batch, road, v, law, feedback, engine, t, states,
                   np.asarray(steer), params, report, ff, gain)


def _result(vehicle, plants, batch, road, v, law, feedback, engine, t, states, steer, params,
            report, ff, gain) -> FollowResult:
    outs = path_outputs(params[:, None, :], v, steer, np.moveaxis(states, 1, 0))
    x, y, psi = states[:, 2], states[:, 3], states[:, 4]
    s_ref = v * t
    # the foot point near s_ref (the window of Road.project), by Newton steps on the exact
    # geometry: O(n) memory for a batch (the sampled window held 65 samples a point)
    s_proj, e, th = geometry.project_near(road.pieces, x, y, np.broadcast_to(s_ref, x.shape))
    he = geometry.wrap_angle(psi - th)
    k_road = np.asarray(road.curvature(s_proj), dtype=float)
    duration = t[-1] - t[0]
    rms = np.sqrt(np.trapezoid(e**2, t, axis=-1) / duration)
    rate = np.max(np.abs(np.diff(steer, axis=-1) / np.diff(t)), axis=-1)
    extra = np.stack([steer, e, he, s_proj, np.broadcast_to(s_ref, x.shape), k_road])
    labels = list(PATH_OUTPUTS) + ["delta", "cross_track_error", "heading_error", "s",
                                   "s_ref", "kappa_road"]
    outputs = np.concatenate([outs, extra])
    st = np.moveaxis(states, 1, 0)
    inputs = steer[None]
    if not batch:
        outputs, st, inputs = outputs[:, 0], st[:, 0], inputs[:, 0]
    resp = ct.TimeResponseData(
        t, outputs, st, inputs, issiso=False, output_labels=labels,
        state_labels=list(PATH_STATES), input_labels=["delta"],
        title=f"follow_road {road.name} at {v:g} m/s: {law}"
              + (f" + {feedback}" if feedback else ""),
        sysname=plants[0].name or "plant", multi_trace=batch, plot_inputs=True,
        trace_labels=[p.name or f"plant {i}" for i, p in enumerate(plants)] if batch else None)

    def pick(a):
        a = np.asarray(a)
        return a if batch else (float(a[0]) if a.ndim == 1 else a[0])

    centres = road.center_of_curvature(s_ref)
    return FollowResult(
        vehicle=vehicle, plant=plants if batch else plants[0], road=road, v_x=v, law=law,
        feedback=feedback, engine=engine, response=resp, time=t,
        cross_track_error=pick(e), heading_error=pick(he), delta=pick(steer), s=pick(s_proj),
        max_cross_track_error=pick(np.max(np.abs(e), axis=-1)), rms_cross_track_error=pick(rms),
        final_heading_error=pick(he[:, -1]), max_steer=pick(np.max(np.abs(steer), axis=-1)),
        max_steer_rate=pick(rate),
        max_lateral_acceleration=pick(np.max(np.abs(outs[PATH_OUTPUTS.index("a_y")]), axis=-1)),
        icr_path=(pick(outs[PATH_OUTPUTS.index("X_0")]), pick(outs[PATH_OUTPUTS.index("Y_0")])),
        road_centers=(np.asarray(centres[0]), np.asarray(centres[1])),
        feasibility=report, feedforward=ff, gain=gain)
