r"""Road following: feed-forward laws, feedback and a mismatched plant.

:func:`follow_road` checks the road first
(:func:`lazyveh_ctrl.feasibility.check_feasibility`), then drives a plant
along the road with one of the laws of :mod:`lazyveh_ctrl.steering`,
optionally with LQR feedback on the path errors, and measures how far it
leaves the road. It runs in three steps, each public for callers that run
many plants on one setup (:func:`lazyveh_ctrl.sweep` does):

1. :func:`prepare_follow` validates the :class:`FollowOptions`, checks the
   road, and builds what every plant shares (:class:`RunSetup`: the time grid,
   the feed-forward, the LQR gain, the closed-loop kernel's setup);
2. :func:`run_follow` simulates plants on it: open loop through
   :func:`lazyveh_ctrl.simulate`, closed loop through the RK4 kernel of
   :mod:`lazyveh_ctrl.core.closedloop` (``engine="fast"``) or
   :func:`control.input_output_response` on
   :func:`lazyveh_ctrl.steering.closed_loop_system` (``engine="control"``);
3. it measures the trajectories against the road into a :class:`FollowResult`:
   the :class:`control.TimeResponseData` and the :class:`FollowMetrics`.

Conventions
-----------
* At a constant speed :math:`v_x` the reference point is at :math:`s = v_x t`
  (as in the chapter); the run lasts ``road.length / v_x``.
* Along a speed profile (``v_x`` a :class:`~lazyveh_ctrl.speed_profile.SpeedProfile`)
  the reference point moves along the road at the profile speed,
  :math:`ds/dt = v_x(s)`, :math:`s(0) = 0`; the plant's forward speed is
  :math:`v_x(t) = v_x(s(t))`; the run ends when :math:`s` reaches the end of
  the road. The chapter's lateral model, eq. (1.14), has no :math:`a_x` term
  and keeps none: the profile changes the speed the LPV model sees, nothing
  else. Every law then runs on the closed-loop kernel, with the speed and
  the scheduled gain at every Runge-Kutta stage and the feed-forward held
  linearly between samples (as at a constant speed): the static law
  :math:`\kappa(s(t))/S_\kappa(v_x(t))`,
  the preview law read where the reference point will be one lag later, the
  exact inverse of the LPV path-curvature dynamics
  (:func:`lazyveh_ctrl.core.closedloop.lpv_response`), and the LQR gains
  scheduled on :math:`v_x(t)` (python-control's ``gainsched`` on the
  ``'control'`` engine).
* A plant with a saturating tire (``plant.tire`` Fiala or Pacejka) runs on
  the same kernel with its tire law in place of eq. (1.14), from its own
  steady turn at :math:`\kappa_0`; the laws still use the linear model.
* The car starts on the road, at the start point, in the plant's steady
  state of the initial road curvature :math:`\kappa_0` (:math:`r = v_x
  \kappa_0`, :math:`v_y = (S_y/S_\kappa)\kappa_0`, eqs. (1.21), (1.40)),
  heading along the road. "Along the road" means by default
  (``initial_heading="course"``) that the velocity of the mass centre is
  tangent to the road, so the body axis is rotated by the side slip,
  :math:`\psi_0 = \theta_0 - \arctan(v_{y0}/v_x)` (Fig. 1.26);
  ``initial_heading="body"`` puts the body axis on the tangent,
  :math:`\psi_0 = \theta_0`, which starts the car with a course error of
  :math:`\beta_0`. On roads that start straight (road 2) both are the same.
* Cross-track error is the signed distance of the mass centre from the
  nearest road point (left positive), searched within 30 m of :math:`s = v_x t`
  (the window of :meth:`lazyveh_ctrl.roads.Road.project`, solved by Newton steps
  from :math:`v_x t`, :func:`lazyveh_ctrl.core.closedloop.track_errors`); heading
  error is :math:`\psi - \theta` there, which includes the side slip.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping, Sequence

import control as ct
import numpy as np

from . import steering
from .core import closedloop
from .core.closedloop import FollowMetrics
from .core.conventions import (
    ENGINES,
    FEEDBACKS,
    LANE_HALF_WIDTH,
    LAWS,
    PATH_OUTPUTS,
    PATH_STATES,
    finite_or_none,
)
from .core.model import LINEAR_TIRE_A_Y
from .errors import (
    InfeasibleRoadError,
    LazyVehError,
    ManeuverError,
    check_option,
    check_positive,
)
from .feasibility import DELTA_MAX, DELTA_RATE_MAX, FeasibilityReport, Limits, check_feasibility
from .maneuvers import Maneuver
from .plant import (
    check_speed,
    path_outputs,
    steady_state_gains,
    steady_state_gains_batch,
    vehicle_params,
)
from .roads import Road
from .simulation import simulate
from .speed_profile import SpeedProfile
from .vehicle import Vehicle

__all__ = [
    "FAILURE_KINDS",
    "INITIAL_HEADINGS",
    "KINK_ACCELERATION",
    "S_SOURCES",
    "FollowMetrics",
    "FollowOptions",
    "FailureLevel",
    "FollowResult",
    "Limits",
    "RunSetup",
    "follow_options",
    "failure_level",
    "follow_road",
    "prepare_follow",
    "road_timepts",
    "run_follow",
]

#: How the car starts (module docstring): velocity or body axis along the road.
INITIAL_HEADINGS = ("course", "body")
#: Arc length the static and preview laws read the road at: ``v_x t`` or the car's own.
S_SOURCES = ("time", "projection")
#: Jump of a_x [m/s^2] at a speed-profile knot above which the knot's time is put on
#: the time grid of a run (:func:`road_timepts`).
KINK_ACCELERATION = 0.01


def road_timepts(road: Road, v_x, dt: float = 0.01, shift: float = 0.0) -> np.ndarray:
    r"""Time grid [s] of a run: step about ``dt`` from 0 to the end of the road.

    At a constant speed the run lasts ``road.length / v_x`` and the grid holds
    the times :math:`s_j/v_x` of the road joins and, with ``shift`` [s] (the
    preview time), :math:`s_j/v_x - \tau`, so that a feed-forward that is
    linear in time between them is held exactly. Along a speed profile the
    run lasts :meth:`SpeedProfile.time` ``(road.length)`` and the grid holds
    the times the reference point passes the joins and the profile's knots
    where :math:`a_x` jumps by more than :data:`KINK_ACCELERATION` (smaller
    kinks, as between the dense knots of a ``limit`` profile, fall inside a
    step: their effect on the path is below 1e-7 m on the chapter's roads).

    Parameters
    ----------
    road : Road
        The road.
    v_x : float or SpeedProfile
        Speed [m/s], or the speed along the road.
    dt : float
        Largest step [s], finite and > 0.
    shift : float or callable
        Preview time :math:`\tau` [s]; along a profile a function
        :math:`\tau(v_x)` of the speed [m/s] -> [s], and the grid also holds
        the times :math:`t_k` with :math:`t_k + \tau(v_x(t_k)) = t_j` at
        which the previewed road passes a join (by fixed-point iteration).

    Returns
    -------
    ndarray
        Strictly increasing times [s].

    Raises
    ------
    ManeuverError
        If ``dt`` is not finite and > 0.
    SpeedProfileError
        A profile that ends before the road.
    """
    dt = check_positive("dt", dt, "s", ManeuverError)
    if isinstance(v_x, SpeedProfile):
        v_x.check_covers(road)
        t_end = float(v_x.time(road.length))
        knots = v_x.kinks(KINK_ACCELERATION)
        knots = knots[knots < road.length]
        t_joins = np.asarray(v_x.time(road.joins))
        kinks = np.concatenate([t_joins, np.asarray(v_x.time(knots))])
        if callable(shift):
            t_k = t_joins.copy()
            for _ in range(4):  # tau changes slowly with the speed: a contraction
                t_k = t_joins - shift(v_x(v_x.arc_length(np.clip(t_k, 0.0, t_end))))
            kinks = np.concatenate([kinks, t_k])
    else:
        v = check_speed(v_x, single=True)
        t_end = road.length / v
        kinks = road.joins / v
        kinks = np.concatenate([kinks, kinks - shift]) if shift else kinks
    n = max(int(math.ceil(t_end / dt - 1e-9)), 1)
    t = np.linspace(0.0, t_end, n + 1)
    t = np.union1d(t, kinks[(kinks > 0) & (kinks < t_end)])
    keep = np.concatenate([np.diff(t) > 1e-9, [True]])
    keep[-1] = True
    t = t[keep]
    t[-1] = t_end
    return t


# -- options ------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class FollowOptions:
    r"""How :func:`follow_road` drives and measures (its keywords, as one value).

    Attributes
    ----------
    law : {'static', 'preview', 'inverse'}
        Feed-forward law (:mod:`lazyveh_ctrl.steering`); ``'static'`` is the
        chapter's :math:`\delta = \kappa(s)/S_\kappa(v_x)`, eq. (1.40).
    feedback : {None, 'lqr'}
        Add gain-scheduled LQR feedback on the path errors.
    engine : {'fast', 'control', 'scipy'}
        Open loop: the engine of :func:`lazyveh_ctrl.simulate`. Closed loop
        (``feedback='lqr'`` or ``s_source='projection'``): ``'fast'`` is the
        RK4 kernel :func:`lazyveh_ctrl.core.closedloop.simulate_closed_loop`,
        ``'control'`` is :func:`control.input_output_response` on
        :func:`lazyveh_ctrl.steering.closed_loop_system` (``feedback='lqr'``
        and ``s_source='time'`` only).
    check : bool
        Refuse infeasible roads and speeds (:func:`check_feasibility` on the
        controller's model).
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
    design : LQRDesign or None
        Gain schedule; default :func:`lazyveh_ctrl.steering.lqr_schedule` of
        the controller's model with ``lqr_limits``.
    lqr_limits : dict or None
        Bryson limits of the LQR (:func:`lazyveh_ctrl.steering.lqr_gain`;
        the ``limits`` keyword of :func:`follow_road`).
    limits : Limits
        Limits of the feasibility check (``a_y_max``, ``delta_max``,
        ``delta_rate_max`` [m/s^2, rad, rad/s]).
    substeps : int
        RK4 steps per output step (closed loop, fast engine).
    solve_ivp_kwargs : dict or None
        Options of the ``'control'`` and ``'scipy'`` engines (default DOP853,
        ``rtol=1e-10, atol=1e-10`` closed loop).
    squeeze : bool or None
        python-control's ``squeeze`` for the metrics of :class:`FollowResult`:
        ``None`` gives one value for one plant and arrays for a sequence,
        ``True`` one value whenever there is one plant, ``False`` arrays always.

    Raises
    ------
    OptionError
        A name outside its allowed set, or a combination that does not run
        (``s_source='projection'`` with ``law='inverse'``; the closed loop on
        ``engine='scipy'``; ``engine='control'`` without LQR or with
        ``s_source='projection'``); the message names the allowed values.
    ManeuverError
        ``dt`` not finite and > 0, ``substeps < 1``.
    TypeError
        A value of the wrong type (``check``, ``squeeze``, ``design``,
        ``limits``, ``substeps``).

    Examples
    --------
    >>> FollowOptions(law="inverse", feedback="lqr").closed_loop
    True
    """

    law: str = "static"
    feedback: str | None = None
    engine: str = "fast"
    check: bool = True
    dt: float = 0.01
    lag: str = "path"
    s_source: str = "time"
    initial_heading: str = "course"
    design: steering.LQRDesign | None = None
    lqr_limits: Mapping | None = None
    limits: Limits = Limits()
    substeps: int = 2
    solve_ivp_kwargs: Mapping | None = None
    squeeze: bool | None = None

    def __post_init__(self):
        check_option("law", self.law, LAWS)
        check_option("feedback", self.feedback, FEEDBACKS)
        check_option("engine", self.engine, ENGINES)
        check_option("lag", self.lag, steering.LAGS)
        check_option("s_source", self.s_source, S_SOURCES)
        check_option("initial_heading", self.initial_heading, INITIAL_HEADINGS)
        if not isinstance(self.check, bool):
            raise TypeError(f"check must be a bool, got {self.check!r}")
        if self.squeeze is not None and not isinstance(self.squeeze, bool):
            raise TypeError(f"squeeze must be None, True or False, got {self.squeeze!r}")
        if self.design is not None and not isinstance(self.design, steering.LQRDesign):
            raise TypeError(f"design must be an LQRDesign or None, got "
                            f"{type(self.design).__name__}")
        if not isinstance(self.limits, Limits):
            raise TypeError(f"limits must be a Limits, got {type(self.limits).__name__}")
        object.__setattr__(self, "dt", check_positive("dt", self.dt, "s", ManeuverError))
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, int | np.integer):
            raise TypeError(f"substeps must be an int, got {self.substeps!r}")
        if self.substeps < 1:
            raise ManeuverError(f"substeps must be >= 1, got {self.substeps}")
        if self.lqr_limits is not None:
            if not isinstance(self.lqr_limits, Mapping):
                raise TypeError(f"limits (of the LQR) must be a dict, got "
                                f"{type(self.lqr_limits).__name__}")
            for key in self.lqr_limits:
                check_option("limits key", key, tuple(steering.BRYSON_LIMITS))
            object.__setattr__(self, "lqr_limits", dict(self.lqr_limits))
        if self.solve_ivp_kwargs is not None:
            object.__setattr__(self, "solve_ivp_kwargs", dict(self.solve_ivp_kwargs))
        if self.law == "inverse":
            check_option("s_source with law 'inverse'", self.s_source, ("time",))
        if self.closed_loop:
            check_option("engine in closed loop", self.engine, ("fast", "control"))
            if self.engine == "control":
                check_option("feedback with engine 'control'", self.feedback, ("lqr",))
                check_option("s_source with engine 'control'", self.s_source, ("time",))

    @property
    def closed_loop(self) -> bool:
        """Whether the steer depends on the state (LQR feedback or the car's own arc length)."""
        return self.feedback == "lqr" or self.s_source == "projection"


#: follow_road's option keywords and their defaults.
_KEYWORDS = {"law": "static", "feedback": None, "engine": "fast", "check": True, "dt": 0.01,
             "lag": "path", "s_source": "time", "initial_heading": "course", "design": None,
             "limits": None, "a_y_max": LINEAR_TIRE_A_Y, "delta_max": DELTA_MAX,
             "delta_rate_max": DELTA_RATE_MAX, "substeps": 2, "solve_ivp_kwargs": None,
             "squeeze": None}


def follow_options(**keywords) -> FollowOptions:
    """A :class:`FollowOptions` from :func:`follow_road`'s option keywords.

    Parameters
    ----------
    **keywords
        ``law, feedback, engine, check, dt, lag, s_source, initial_heading,
        design, limits`` (the LQR's Bryson limits), ``a_y_max, delta_max,
        delta_rate_max`` (the feasibility :class:`Limits`), ``substeps,
        solve_ivp_kwargs, squeeze``; the others keep their defaults.

    Returns
    -------
    FollowOptions

    Raises
    ------
    TypeError
        An unknown keyword.

    Examples
    --------
    >>> follow_options(law="preview", a_y_max=3.0).limits.a_y_max
    3.0
    """
    unknown = sorted(set(keywords) - set(_KEYWORDS))
    if unknown:
        raise TypeError(f"unknown follow option(s) {unknown}; allowed: {', '.join(_KEYWORDS)}")
    kw = {**_KEYWORDS, **keywords}
    return FollowOptions(
        law=kw["law"], feedback=kw["feedback"], engine=kw["engine"], check=kw["check"],
        dt=kw["dt"], lag=kw["lag"], s_source=kw["s_source"],
        initial_heading=kw["initial_heading"], design=kw["design"], lqr_limits=kw["limits"],
        limits=Limits(kw["a_y_max"], kw["delta_max"], kw["delta_rate_max"]),
        substeps=kw["substeps"], solve_ivp_kwargs=kw["solve_ivp_kwargs"],
        squeeze=kw["squeeze"])


# -- step 1: prepare ------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class RunSetup:
    """What every plant of a run shares: the result of :func:`prepare_follow`.

    Attributes
    ----------
    vehicle : Vehicle
        The controller's model.
    road : Road
        The road.
    v_x : float
        Speed [m/s].
    options : FollowOptions
        The options.
    feasibility : FeasibilityReport
        The road checked at ``v_x`` on ``vehicle``.
    timepts : ndarray
        Output times [s] (:func:`road_timepts`).
    feedforward : lazyveh_ctrl.steering.FeedForward
        The feed-forward steer and the model's nominal response.
    design : LQRDesign or None
        The gain schedule (feedback only).
    gain : ndarray or None
        The LQR gain at ``v_x`` (:data:`lazyveh_ctrl.steering.ERROR_STATES` order).
    error_ref : ndarray or None
        The model's nominal path errors, shape (4, n_t) (closed loop only).
    kernel : lazyveh_ctrl.core.closedloop.ClosedLoopSetup or None
        The closed-loop kernel's setup (closed loop on the fast engine, and
        every run along a speed profile on the fast engine).
    profile : SpeedProfile or None
        The speed profile (None at constant speed; then ``v_x`` is the speed,
        else the speed at the start).
    s_ref : ndarray
        The reference point's arc length at ``timepts`` [m].
    speed : ndarray
        :math:`v_x` at ``timepts`` [m/s].
    """

    vehicle: Vehicle
    road: Road
    v_x: float
    options: FollowOptions
    feasibility: FeasibilityReport
    timepts: np.ndarray
    feedforward: steering.FeedForward
    design: steering.LQRDesign | None
    gain: np.ndarray | None
    error_ref: np.ndarray | None
    kernel: closedloop.ClosedLoopSetup | None
    profile: SpeedProfile | None = None
    s_ref: np.ndarray | None = None
    speed: np.ndarray | None = None

    def initial_errors(self, params) -> np.ndarray:
        r"""Initial path errors ``(v_y, r, e_y, e_psi, e_x)`` of plants, shape (n, 5).

        The plant's steady state of the initial road curvature
        :math:`\kappa_0` (eqs. (1.21), (1.40), from
        :func:`lazyveh_ctrl.plant.steady_state_gains_batch`; zero on a road
        that starts straight, at any speed), on the road, and :math:`e_\psi =
        -\arctan(v_y/v_x)` or 0 by ``options.initial_heading``.

        Parameters
        ----------
        params : array_like, shape (n, 6)
            Plant parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`).

        Returns
        -------
        ndarray, shape (n, 5)
            [m/s, rad/s, m, rad, m].

        Raises
        ------
        CriticalSpeedError
            A plant at or above its critical speed on a road that starts curved.
        """
        p = np.atleast_2d(np.asarray(params, dtype=float))
        v = self.v_x
        k0 = float(self.road.curvature(0.0))
        out = np.zeros((p.shape[0], 5))
        if k0 != 0.0:
            gains = steady_state_gains_batch(p, np.full(p.shape[0], v))
            delta = k0 / gains[:, 4]
            out[:, 0], out[:, 1] = gains[:, 0] * delta, gains[:, 1] * delta
        if self.options.initial_heading == "course":
            out[:, 3] = -np.arctan2(out[:, 0], v)
        return out

    def initial_states(self, params) -> np.ndarray:
        """Initial states ``(v_y, r, X, Y, psi)`` of plants on the road, shape (n, 5).

        Parameters
        ----------
        params : array_like, shape (n, 6)
            Plant parameters.

        Returns
        -------
        ndarray, shape (n, 5)
            [m/s, rad/s, m, m, rad], see :meth:`initial_errors`.
        """
        err = self.initial_errors(params)
        x0, y0 = self.road.position(0.0)
        out = np.empty_like(err)
        out[:, :2] = err[:, :2]
        out[:, 2], out[:, 3] = float(x0), float(y0)
        out[:, 4] = float(self.road.heading(0.0)) + err[:, 3]
        return out


def prepare_follow(vehicle: Vehicle, road: Road, v_x, options: FollowOptions | None = None
                   ) -> RunSetup:
    r"""Step 1 of :func:`follow_road`: check the road and build what every plant shares.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model: the feed-forward and the LQR gains use it.
    road : Road
        The road.
    v_x : float or SpeedProfile
        Constant speed [m/s], or the speed along the road.
    options : FollowOptions, optional
        Default ``FollowOptions()``.

    Returns
    -------
    RunSetup

    Raises
    ------
    InfeasibleRoadError
        If ``options.check`` and the road is infeasible at ``v_x`` (the
        message lists the reasons).
    OperatingPointError
        A bad ``v_x``.
    TypeError
        ``vehicle``, ``road`` or ``options`` of the wrong type.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle, roads
    >>> setup = prepare_follow(Vehicle.from_preset("chapter"), roads.chapter_road_2(), 22.0,
    ...                        FollowOptions(law="inverse", feedback="lqr"))
    >>> setup.kernel is not None, float(setup.timepts[-1]) == roads.chapter_road_2().length / 22
    (True, True)
    """
    if not isinstance(vehicle, Vehicle):
        raise TypeError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    if not isinstance(road, Road):
        raise TypeError(f"road must be a Road, got {type(road).__name__}")
    opts = FollowOptions() if options is None else options
    if not isinstance(opts, FollowOptions):
        raise TypeError(f"options must be a FollowOptions, got {type(opts).__name__}")
    if isinstance(v_x, SpeedProfile):
        return _prepare_profile(vehicle, road, v_x, opts)
    v = check_speed(v_x, single=True)
    report = check_feasibility(vehicle, road, v, **dataclasses.asdict(opts.limits))
    _refuse_infeasible(opts, report, vehicle, road, f"v_x = {v:g} m/s")
    tau = steering.preview_time(vehicle, v, opts.lag) if opts.law == "preview" else 0.0
    t = road_timepts(road, v, opts.dt, tau)
    ff = steering.feedforward(vehicle, road, v, t, opts.law, lag=opts.lag)
    design = gain = eref = kernel = None
    if opts.feedback == "lqr":
        design = opts.design or steering.lqr_schedule(vehicle, limits=opts.lqr_limits)
        gain = design.gain(v)
    if opts.closed_loop:
        eref = ff.error_reference(vehicle)
        if opts.engine == "fast":
            steer_of_s = None
            if opts.s_source == "projection":
                s_knots = np.union1d(np.linspace(0.0, road.length, 2001), road.joins)
                s_knots = np.concatenate([[-1e6], s_knots, [road.length + 1e6]])
                k_knots = np.asarray(road.curvature(np.clip(s_knots + v * ff.preview_time, 0.0,
                                                            road.length)))
                steer_of_s = (s_knots, k_knots / steering.curvature_gain(vehicle, v))
            kernel = closedloop.closed_loop_setup(road.pieces, v, t, ff.delta, gain, eref,
                                                  steer_of_s=steer_of_s,
                                                  substeps=int(opts.substeps))
    return RunSetup(vehicle=vehicle, road=road, v_x=v, options=opts, feasibility=report,
                    timepts=t, feedforward=ff, design=design, gain=gain, error_ref=eref,
                    kernel=kernel, s_ref=v * t, speed=np.full(t.size, v))


def _refuse_infeasible(opts, report, vehicle, road, where: str) -> None:
    if opts.check and not report.feasible:
        raise InfeasibleRoadError(
            f"road {road.name!r} is infeasible at {where} for vehicle "
            f"{vehicle.name or '(unnamed)'}: " + "; ".join(report.warnings)
            + " (pass check=False to simulate anyway)")


def _prepare_profile(vehicle: Vehicle, road: Road, profile: SpeedProfile,
                     opts: FollowOptions) -> RunSetup:
    """:func:`prepare_follow` along a speed profile: every law on the closed-loop kernel."""
    profile.check_covers(road)
    profile.check_below_critical(vehicle)
    report = check_feasibility(vehicle, road, profile, **dataclasses.asdict(opts.limits))
    _refuse_infeasible(opts, report, vehicle, road,
                       f"the speed profile {profile.name or '(unnamed)'}")
    shift = 0.0
    if opts.law == "preview":
        def shift(v):
            return steering.preview_time(vehicle, v, opts.lag)
    t = road_timepts(road, profile, opts.dt, shift)
    every = 2 * int(opts.substeps)
    tf = closedloop.stage_times(t, int(opts.substeps))
    # the law held linearly between the output samples, as at a constant speed; the speed
    # and the scheduled gain at every stage
    ff = steering.feedforward(vehicle, road, profile, t, opts.law, lag=opts.lag,
                              substeps=int(opts.substeps))
    s_f = np.minimum(profile.arc_length(np.minimum(tf, tf[-1])), road.length)
    v_f = np.asarray(profile(s_f), dtype=float)
    design = gain = gains = None
    if opts.feedback == "lqr":
        design = opts.design or steering.lqr_schedule(vehicle, limits=opts.lqr_limits)
        gains = design.gain(v_f)
        gain = gains[0]
    eref = ff.error_reference(vehicle) if opts.closed_loop else None
    kernel = None
    if opts.engine == "fast":
        steer_of_s = None
        if opts.s_source == "projection":
            s_knots = np.union1d(np.linspace(0.0, road.length, 2001), road.joins)
            tau = 0.0
            if opts.law == "preview":
                tau = steering.preview_time(vehicle, profile(s_knots), opts.lag)
            end = float(profile.time(road.length))
            ahead = np.minimum(profile.arc_length(np.minimum(profile.time(s_knots) + tau, end)),
                               road.length)
            d_knots = (np.asarray(road.curvature(ahead))
                       / steady_state_gains(vehicle, profile(ahead), "kappa"))
            s_knots = np.concatenate([[-1e6], s_knots, [road.length + 1e6]])
            steer_of_s = (s_knots, np.concatenate([d_knots[:1], d_knots, d_knots[-1:]]))
        kernel = closedloop.closed_loop_setup(
            road.pieces, v_f, t, ff.delta, gains, eref, steer_of_s=steer_of_s,
            substeps=int(opts.substeps), arc_length=s_f)
    return RunSetup(vehicle=vehicle, road=road, v_x=float(ff.v_x[0]), options=opts,
                    feasibility=report, timepts=t, feedforward=ff, design=design, gain=gain,
                    error_ref=eref, kernel=kernel, profile=profile, s_ref=s_f[::every],
                    speed=ff.v_x.copy())


# -- step 2: run ----------------------------------------------------------------------

def _plants(plant, vehicle) -> tuple[bool, list]:
    batch = plant is not None and not isinstance(plant, Vehicle)
    plants = list(plant) if batch else [plant or vehicle]
    if not plants or not all(isinstance(p, Vehicle) for p in plants):
        raise TypeError("plant must be a Vehicle or a non-empty sequence of Vehicle")
    return batch, plants


def _run_open_loop(setup: RunSetup, plants, batch, params):
    t, opts = setup.timepts, setup.options
    x0 = setup.initial_states(params)
    vx = setup.speed
    delta = setup.feedforward.delta
    maneuver = ([Maneuver(t, vx, delta, x0=x) for x in x0] if batch
                else Maneuver(t, vx, delta, x0=x0[0]))
    # only the states: the outputs are computed once, from them, in the metrics step
    resp = simulate(plants if batch else plants[0], maneuver, timepts=t, engine=opts.engine,
                    solve_ivp_kwargs=opts.solve_ivp_kwargs, signals=list(PATH_STATES))
    y = np.asarray(resp.y)  # (state, trace, time) for a batch
    states = np.moveaxis(y, 1, 0) if batch else y[None]
    return states, np.broadcast_to(delta, (len(plants), t.size))


def _run_control(setup: RunSetup, plants, params):
    t = setup.timepts
    kwargs = dict(setup.options.solve_ivp_kwargs or {"rtol": 1e-10, "atol": 1e-10})
    method = kwargs.pop("method", "DOP853")
    # one interconnection; each plant enters as python-control params
    cl = steering.closed_loop_system(setup.vehicle, setup.road, design=setup.design)
    u = np.vstack([setup.speed, setup.feedforward.delta, setup.error_ref])
    states, steer = [], []
    for p, x in zip(plants, setup.initial_states(params), strict=True):
        # the plant's states, then the reference point's arc length (road_errors.s_ref)
        resp = ct.input_output_response(cl, t, u, np.append(x, 0.0), params=vehicle_params(p),
                                        solve_ivp_method=method, solve_ivp_kwargs=kwargs)
        if not resp.success:
            raise RuntimeError(f"python-control integration failed: {resp.message}")
        states.append(np.asarray(resp.states)[:5])
        steer.append(np.asarray(resp.outputs["delta"]))
    return np.array(states), np.array(steer)


def _tire_rhs(tire, rows, a_x):
    r"""Eq. (1.14) with a tire law: ``(v_y, r, delta, v_x, j) -> (dv_y, dr)``.

    ``rows`` are the plants' parameters, shape (6,) (Python floats in and out)
    or (n, 6) (arrays of n plants, one tire law). The axle loads and
    stiffnesses are those of :func:`lazyveh_ctrl.tires.axle_forces`
    (:func:`lazyveh_ctrl.nonlinear.nonlinear_rhs`), computed once per distinct
    :math:`a_x`; the slips are eqs. (1.2), (1.6) in their small-angle form.
    """
    from . import tires

    rows = np.asarray(rows, dtype=float)
    one = rows.ndim == 1
    m, a1, a2, iz = ((float(q) for q in rows[:4]) if one else
                     (np.ascontiguousarray(rows[:, k]) for k in range(4)))
    model = tire.model
    shape_c = None if tire.shape_c is None else np.asarray(tire.shape_c, dtype=float)
    shape_e = None if tire.shape_e is None else np.asarray(tire.shape_e, dtype=float)
    axles = {ax: (tires.axle_loads(rows, ax, tire.cg_height),
                  tires.axle_stiffness(rows, ax, tire.cg_height)) for ax in set(a_x)}

    def rhs(v_y, r, delta, v_x, j):
        loads, stiffness = axles[a_x[j]]
        alpha = np.stack([(v_y + a1 * r) / v_x - delta, (v_y - a2 * r) / v_x], axis=-1)
        f = tires.lateral_force(model, alpha, loads, tire.mu, stiffness, shape_c, shape_e)
        f1, f2 = f.tolist() if one else (f[:, 0], f[:, 1])
        return (f1 + f2) / m - r * v_x, (a1 * f1 - a2 * f2) / iz

    return rhs


def _run_saturating(setup: RunSetup, plants, params):
    """Plants with a saturating tire: the kernel with the tire law for eq. (1.14).

    The plants of one tire law run as one batch.
    """
    from .nonlinear import nonlinear_steady_state

    opts = setup.options
    check_option("engine with a saturating-tire plant", opts.engine, ("fast",))
    kernel = setup.kernel
    if kernel is None:  # open loop at a constant speed: the feed-forward on the kernel
        kernel = closedloop.closed_loop_setup(setup.road.pieces, setup.v_x, setup.timepts,
                                              setup.feedforward.delta,
                                              substeps=int(opts.substeps))
    tf = closedloop.stage_times(setup.timepts, int(opts.substeps))
    a_x = [0.0] * tf.size
    if setup.profile is not None:  # a_x at every stage, for the load transfer
        prof = setup.profile
        s_f = np.minimum(prof.arc_length(tf), setup.road.length)
        a_x = np.asarray(prof.acceleration(s_f), dtype=float).tolist()
    k0 = float(setup.road.curvature(0.0))
    x0 = setup.initial_errors(params)
    for i, p in enumerate(plants):
        if p.tire.model != "linear" and k0 != 0.0:
            # the saturating plant's own steady turn at kappa(0), a_y = v_x^2 kappa
            ss = nonlinear_steady_state(p, setup.v_x, a_y=setup.v_x**2 * k0, a_x=a_x[0])
            x0[i, 0], x0[i, 1] = float(ss.v_y), float(ss.r)
            if opts.initial_heading == "course":
                x0[i, 3] = -math.atan2(x0[i, 0], setup.v_x)
    n_t = setup.timepts.size
    states, steer = np.empty((len(plants), 5, n_t)), np.empty((len(plants), n_t))
    groups: dict = {}
    for i, p in enumerate(plants):
        groups.setdefault(p.tire, []).append(i)
    for tire, idx in groups.items():
        rows = params[idx] if len(idx) > 1 else params[idx[0]]
        # linear-tire plants of a mixed batch: eq. (1.14) itself, as they run alone
        rhs = None if tire.model == "linear" else _tire_rhs(tire, rows, a_x)
        x, d = closedloop.simulate_closed_loop(kernel, rows, x0[idx], plant_rhs=rhs)
        states[idx], steer[idx] = x, d
    return states, steer


def run_follow(setup: RunSetup, plant: Vehicle | Sequence[Vehicle] | None = None
               ) -> FollowResult:
    """Steps 2 and 3 of :func:`follow_road`: simulate plants on a setup and measure them.

    Parameters
    ----------
    setup : RunSetup
        From :func:`prepare_follow`.
    plant : Vehicle or sequence of Vehicle, optional
        The simulated car(s); default the controller's model. A sequence runs
        as one vectorised batch.

    Returns
    -------
    FollowResult

    Raises
    ------
    TypeError
        ``plant`` of the wrong type.
    """
    if not isinstance(setup, RunSetup):
        raise TypeError(f"setup must be a RunSetup (prepare_follow), got "
                        f"{type(setup).__name__}")
    batch, plants = _plants(plant, setup.vehicle)
    params = np.array([p.params for p in plants])
    opts = setup.options
    if any(p.tire.model != "linear" for p in plants):
        states, steer = _run_saturating(setup, plants, params)
    elif setup.kernel is None and not opts.closed_loop:
        states, steer = _run_open_loop(setup, plants, batch, params)
    elif opts.engine == "fast":
        states, steer = closedloop.simulate_closed_loop(setup.kernel, params,
                                                        setup.initial_errors(params))
    else:
        states, steer = _run_control(setup, plants, params)
    return _measure(setup, plants, batch, params, states, np.asarray(steer))


# -- step 3: metrics --------------------------------------------------------------------

_EXTRA_OUTPUTS = ("delta", "cross_track_error", "heading_error", "s", "s_ref", "kappa_road",
                  "v_x")


def _measure(setup: RunSetup, plants, batch, params, states, steer) -> FollowResult:
    t, v, road = setup.timepts, setup.v_x, setup.road
    outs = path_outputs(params[:, None, :], setup.speed, steer, np.moveaxis(states, 1, 0))
    for i, p in enumerate(plants):
        if p.tire.model != "linear":  # a_y of the tire law, (F_y1 + F_y2)/m (eq. 1.10)
            from .nonlinear import nonlinear_path_outputs

            a_x = setup.feedforward.a_x
            outs[PATH_OUTPUTS.index("a_y"), i] = nonlinear_path_outputs(
                p.tire.model, params[i], p.tire.law_params(), setup.speed, steer[i],
                states[i], a_x, signals=["a_y"])[0]
    s_proj, e, he = closedloop.track_errors(road.pieces, v, t, states[:, 2], states[:, 3],
                                            states[:, 4], s_ref=setup.s_ref)
    s_ref = np.broadcast_to(setup.s_ref, e.shape)
    speed = np.broadcast_to(setup.speed, e.shape)
    k_road = np.asarray(road.curvature(s_proj), dtype=float)
    metrics = FollowMetrics.from_series(t, e, he, steer, outs[PATH_OUTPUTS.index("a_y")])
    outputs = np.concatenate([outs, np.stack([steer, e, he, s_proj, s_ref, k_road, speed])])
    st, inputs = np.moveaxis(states, 1, 0), steer[None]
    if not batch:
        outputs, st, inputs = outputs[:, 0], st[:, 0], inputs[:, 0]
    opts = setup.options
    resp = ct.TimeResponseData(
        t, outputs, st, inputs, issiso=False, output_labels=list(PATH_OUTPUTS + _EXTRA_OUTPUTS),
        state_labels=list(PATH_STATES), input_labels=["delta"],
        title=f"follow_road {road.name} at "
              + (f"{v:g} m/s" if setup.profile is None else
                 f"speed profile {setup.profile.name or '(unnamed)'}") + f": {opts.law}"
              + (f" + {opts.feedback}" if opts.feedback else ""),
        sysname=plants[0].name or "plant", multi_trace=batch, plot_inputs=True,
        squeeze=opts.squeeze,
        trace_labels=[p.name or f"plant {i}" for i, p in enumerate(plants)] if batch else None)
    return FollowResult(response=resp, metrics=metrics, vehicle=setup.vehicle,
                        plant=plants if batch else plants[0], road=road,
                        v_x=v if setup.profile is None else None, options=opts,
                        feasibility=setup.feasibility, feedforward=setup.feedforward,
                        gain=setup.gain, profile=setup.profile)


@dataclasses.dataclass(frozen=True, eq=False)
class FollowResult:
    """Outcome of :func:`follow_road`: the time response and the metrics.

    Attributes
    ----------
    response : control.TimeResponseData
        Signals by name: the plant outputs of :func:`lazyveh_ctrl.path_model`
        (``v_y, r, X, Y, psi, beta, a_y, kappa, x_0, y_0, X_0, Y_0``) and
        ``delta`` [rad], ``cross_track_error`` [m], ``heading_error`` [rad],
        ``s`` [m] (projected arc length), ``s_ref`` [m] (the reference
        point's arc length: :math:`v_x t`, or the profile's :math:`s(t)`),
        ``kappa_road`` [1/m] at ``s``, and ``v_x`` [m/s] (the plant's
        speed); input ``delta``. For a batch of plants
        the series have a trace axis (python-control's multi-trace data).
    metrics : FollowMetrics
        One value per plant, arrays of shape (n_traces,). The properties
        ``max_cross_track_error``, ``rms_cross_track_error``,
        ``final_heading_error``, ``max_steer``, ``max_steer_rate`` and
        ``max_lateral_acceleration`` give them with ``options.squeeze``
        applied (one value for one plant by default).
    vehicle : Vehicle
        The controller's model.
    plant : Vehicle or list of Vehicle
        The simulated car(s).
    road : Road
    v_x : float or None
        Speed [m/s]; None along a speed profile (then see ``speed``).
    options : FollowOptions
    feasibility : FeasibilityReport
    feedforward : lazyveh_ctrl.steering.FeedForward
    gain : ndarray or None
        LQR gain at ``v_x`` (:data:`lazyveh_ctrl.steering.ERROR_STATES` order;
        at the start along a profile).
    profile : SpeedProfile or None
        The speed profile driven (None at constant speed).
    """

    response: ct.TimeResponseData
    metrics: FollowMetrics
    vehicle: Vehicle
    plant: Vehicle | list
    road: Road
    v_x: float
    options: FollowOptions
    feasibility: FeasibilityReport
    feedforward: steering.FeedForward
    gain: np.ndarray | None = None
    profile: SpeedProfile | None = None

    # settings
    @property
    def law(self) -> str:
        """The feed-forward law."""
        return self.options.law

    @property
    def feedback(self) -> str | None:
        """``'lqr'`` or None."""
        return self.options.feedback

    @property
    def engine(self) -> str:
        """The engine."""
        return self.options.engine

    @property
    def batch(self) -> bool:
        """Whether the plant was a sequence (multi-trace series, metric arrays)."""
        return not isinstance(self.plant, Vehicle)

    # series
    @property
    def time(self) -> np.ndarray:
        """Sample times [s]."""
        return self.response.time

    def _signal(self, name):
        return np.asarray(self.response.outputs[name])

    @property
    def cross_track_error(self) -> np.ndarray:
        """Cross-track error [m], shape (n_t,) or (n_traces, n_t)."""
        return self._signal("cross_track_error")

    @property
    def heading_error(self) -> np.ndarray:
        """Heading error [rad] at the projected point."""
        return self._signal("heading_error")

    @property
    def delta(self) -> np.ndarray:
        """Applied steer [rad] (linear between samples)."""
        return self._signal("delta")

    @property
    def s(self) -> np.ndarray:
        """Projected arc length [m]."""
        return self._signal("s")

    @property
    def s_ref(self) -> np.ndarray:
        """The reference point's arc length [m]: :math:`v_x t`, or :math:`s(t)` of the profile."""
        return self._signal("s_ref")

    @property
    def speed(self) -> np.ndarray:
        """The plant's forward speed :math:`v_x(t)` [m/s]."""
        return self._signal("v_x")

    @property
    def duration(self) -> float:
        """Length of the run [s]."""
        return float(self.time[-1] - self.time[0])

    @property
    def icr_path(self) -> tuple:
        """Global ICR ``(X_0, Y_0)`` [m] (inf on straights), eqs. (1.48)-(1.49)."""
        return self._signal("X_0"), self._signal("Y_0")

    @functools.cached_property
    def road_centers(self) -> tuple:
        """Road centres of curvature at ``s_ref`` [m] (nan on straights), eq. (1.99)."""
        s_ref = self.s_ref if self.s_ref.ndim == 1 else self.s_ref[0]
        x, y = self.road.center_of_curvature(s_ref)
        return np.asarray(x), np.asarray(y)

    # metrics, squeezed
    def _metric(self, name):
        return self.metrics.squeezed(name, self.options.squeeze, multi_trace=self.batch)

    @property
    def max_cross_track_error(self):
        """Max of ``|cross_track_error|`` [m]."""
        return self._metric("max_cross_track_error")

    @property
    def rms_cross_track_error(self):
        """Time-weighted RMS of the cross-track error [m]."""
        return self._metric("rms_cross_track_error")

    @property
    def final_heading_error(self):
        """Heading error at the end [rad]."""
        return self._metric("final_heading_error")

    @property
    def max_steer(self):
        """Max ``|delta|`` [rad]."""
        return self._metric("max_steer")

    @property
    def max_steer_rate(self):
        """Max ``|d delta/dt|`` of the linearly held steer [rad/s]."""
        return self._metric("max_steer_rate")

    @property
    def max_lateral_acceleration(self):
        """Max ``|a_y|`` [m/s^2], eq. (1.69)."""
        return self._metric("max_lateral_acceleration")

    def to_dict(self) -> dict:
        """JSON-ready summary in SI units (metrics and settings, no series).

        Metrics are numbers for one plant and lists for a batch (None where
        not finite), as :func:`lazyveh_ctrl.core.conventions.finite_or_none`.
        """
        metrics = {f.name: finite_or_none(self._metric(f.name))
                   for f in dataclasses.fields(FollowMetrics)}
        # one plant's series: the speed and the reference are the same for every plant
        speed, s_ref = (q if q.ndim == 1 else q[0] for q in (self.speed, self.s_ref))
        tau = self.feedforward.preview_time
        if np.ndim(tau):
            tau = {"min": float(np.min(tau)), "max": float(np.max(tau))}
        a_x = (0.0 if self.profile is None else
               float(np.max(np.abs(self.profile.acceleration(s_ref)))))
        return {
            "road": self.road.name, "vehicle": self.vehicle.name,
            "plant": self.plant.name if isinstance(self.plant, Vehicle)
            else [p.name for p in self.plant],
            "v_x": self.v_x,
            "speed_profile": None if self.profile is None else self.profile.name,
            "speed": {"min": float(np.min(speed)), "max": float(np.max(speed)),
                      "mean": float(self.road.length / self.duration)},
            "duration": self.duration, "max_longitudinal_acceleration": a_x,
            "law": self.law, "feedback": self.feedback or "none",
            "engine": self.engine, **metrics,
            "preview_time": tau,
            "gain": None if self.gain is None else self.gain.tolist(),
            "feasible": self.feasibility.feasible, "warnings": list(self.feasibility.warnings),
        }  # fmt: skip


# -- the convenient form --------------------------------------------------------------

def follow_road(vehicle: Vehicle, road: Road, v_x, law: str = "static",
                feedback: str | None = None, plant: Vehicle | Sequence[Vehicle] | None = None,
                engine: str = "fast", check: bool = True, *,
                options: FollowOptions | None = None, dt: float = 0.01, lag: str = "path",
                s_source: str = "time", initial_heading: str = "course",
                design: steering.LQRDesign | None = None, limits: dict | None = None,
                a_y_max: float = LINEAR_TIRE_A_Y, delta_max: float = DELTA_MAX,
                delta_rate_max: float = DELTA_RATE_MAX, substeps: int = 2,
                solve_ivp_kwargs: dict | None = None, squeeze: bool | None = None
                ) -> FollowResult:
    r"""Drive a plant along a road, at a constant speed or along a speed profile.

    :func:`prepare_follow` then :func:`run_follow`. The options come either
    as keywords (the fields of :class:`FollowOptions`, below) or as
    ``options``, not both.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model: the feed-forward and the LQR gains use it.
    road : Road
        The road.
    v_x : float or SpeedProfile
        Constant speed [m/s], or the speed along the road (see the module
        docstring's conventions).
    law : {'static', 'preview', 'inverse'}
        Feed-forward law (:mod:`lazyveh_ctrl.steering`); ``'static'`` is the
        chapter's :math:`\delta = \kappa(s)/S_\kappa(v_x)`, eq. (1.40).
    feedback : {None, 'lqr'}
        Add gain-scheduled LQR feedback on the path errors.
    plant : Vehicle or sequence of Vehicle, optional
        The simulated car(s); default ``vehicle``. A sequence runs as one
        vectorised batch (plants with a saturating tire in one batch per tire law).
    engine : {'fast', 'control', 'scipy'}
        See :class:`FollowOptions`.
    check : bool
        Refuse infeasible roads and speeds (:func:`check_feasibility` on
        ``vehicle``).
    options : FollowOptions, optional
        All the options at once, instead of the keywords.
    dt, lag, s_source, initial_heading, design, substeps, solve_ivp_kwargs, squeeze
        See :class:`FollowOptions`.
    limits : dict, optional
        Bryson limits of the LQR (:func:`lazyveh_ctrl.steering.lqr_gain`),
        :attr:`FollowOptions.lqr_limits`.
    a_y_max, delta_max, delta_rate_max : float
        Limits for the feasibility check [m/s^2, rad, rad/s],
        :attr:`FollowOptions.limits`.

    Returns
    -------
    FollowResult

    Raises
    ------
    InfeasibleRoadError
        If ``check`` and the road is infeasible at ``v_x`` (message lists the
        reasons).
    SpeedProfileError
        A profile that ends before the road.
    OperatingPointError
        A bad speed, or a profile that reaches the critical speed of an
        oversteer ``vehicle``.
    OptionError
        An unknown ``law``, ``feedback``, ``engine``, ``lag``, ``s_source``,
        ``initial_heading`` or ``limits`` key, or options that do not run
        together (:class:`FollowOptions`).
    TypeError
        ``options`` together with option keywords.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle, roads
    >>> car = Vehicle.from_preset("chapter")
    >>> res = follow_road(car, roads.chapter_road_2(), 22.0, law="inverse")
    >>> bool(res.max_cross_track_error < 0.05)
    True
    """
    keywords = {"law": law, "feedback": feedback, "engine": engine, "check": check, "dt": dt,
                "lag": lag, "s_source": s_source, "initial_heading": initial_heading,
                "design": design, "limits": limits, "a_y_max": a_y_max,
                "delta_max": delta_max, "delta_rate_max": delta_rate_max,
                "substeps": substeps, "solve_ivp_kwargs": solve_ivp_kwargs,
                "squeeze": squeeze}
    if options is None:
        options = follow_options(**keywords)
    else:
        given = sorted(k for k, val in keywords.items()
                       if val is not _KEYWORDS[k] and val != _KEYWORDS[k])
        if given:
            raise TypeError(f"give the options either as options= or as keywords, not both; "
                            f"got options and {given}")
    return run_follow(prepare_follow(vehicle, road, v_x, options), plant)


# -- where a law stops following ---------------------------------------------------------

#: The kinds of level :func:`failure_level` raises: a constant speed [m/s], or the
#: ``a_y_max`` [m/s^2] of a ``limit`` speed profile.
FAILURE_KINDS = ("speed", "a_y_max")


@dataclasses.dataclass(frozen=True)
class FailureLevel:
    r"""Where a steering law stops following a road (:func:`failure_level`).

    Attributes
    ----------
    law : str
    feedback : str or None
    kind : {'speed', 'a_y_max'}
        What was raised: a constant speed [m/s], or the ``a_y_max`` [m/s^2] of
        the ``limit`` profile.
    levels : ndarray
        The levels run, increasing [m/s or m/s^2].
    max_cross_track_error : ndarray
        The run's max :math:`|e|` at each level [m] (inf where the run left
        every bound: a spin or an overflow).
    lane_half_width : float
        The bound [m] past which the car has left the road.
    failed_at : float or None
        The lowest level run whose error passes the bound (refined by
        bisection to ``tolerance``); None if the car stays on the road at
        every level.
    on_road_up_to : float
        The highest level below ``failed_at`` (or the highest run) at which
        the car stays on the road; 0 if it leaves the road already at the
        lowest level run (then ``failed_at`` is that level, an upper bound).
    predicted : float
        The linear model's prediction: the highest level at which the nominal
        road check (:func:`lazyveh_ctrl.feasibility.check_feasibility` on the
        controller's model, default limits, so :math:`a_{y,max}` = 0.5 g) passes.
    """

    law: str
    feedback: str | None
    kind: str
    levels: np.ndarray
    max_cross_track_error: np.ndarray
    lane_half_width: float
    failed_at: float | None
    on_road_up_to: float
    predicted: float

    def to_dict(self) -> dict:
        """The levels and the verdict as JSON numbers (SI units)."""
        return {"law": self.law, "feedback": self.feedback or "none", "kind": self.kind,
                "levels": self.levels.tolist(),
                "max_cross_track_error": finite_or_none(self.max_cross_track_error),
                "lane_half_width": self.lane_half_width, "failed_at": self.failed_at,
                "on_road_up_to": self.on_road_up_to, "predicted": self.predicted}


def _level_run(vehicle, road, plant, kind, level, law, feedback, dt, profile_limits):
    from . import speed_profile

    if kind == "speed":
        v = level
    else:
        v = speed_profile.limit(vehicle, road, a_y_max=level, **profile_limits)
    res = follow_road(vehicle, road, v, law=law, feedback=feedback, plant=plant,
                      check=False, dt=dt)
    e = float(res.max_cross_track_error)
    return e if math.isfinite(e) else math.inf


def failure_level(vehicle: Vehicle, road: Road, levels, *, plant: Vehicle | None = None,
                  law: str = "static", feedback: str | None = None, kind: str = "speed",
                  lane_half_width: float = LANE_HALF_WIDTH, tolerance: float = 0.1,
                  dt: float = 0.02, a_x_min: float = -3.0, a_x_max: float = 2.0,
                  v_max: float | None = None) -> FailureLevel:
    r"""Raise the speed, or the a_y of a speed profile, until a law drives the car off the road.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model (linear: the laws and the LQR use it).
    road : Road
        The road.
    levels : array_like
        Increasing levels to run: constant speeds [m/s] (``kind='speed'``) or
        ``a_y_max`` values [m/s^2] of the ``limit`` profile (``kind='a_y_max'``).
    plant : Vehicle, optional
        The simulated car, typically with a saturating tire (``Vehicle.tire``);
        default ``vehicle``.
    law, feedback
        As :func:`follow_road`.
    kind : {'speed', 'a_y_max'}
        What the levels are.
    lane_half_width : float
        The car has left the road when its max cross-track error passes this
        bound [m] (default :data:`lazyveh_ctrl.core.conventions.LANE_HALF_WIDTH`).
    tolerance : float
        Bisection between the last level on the road and the first off it,
        down to this width [m/s or m/s^2].
    dt : float
        Output step of the runs [s].
    a_x_min, a_x_max, v_max : float
        The other limits of the ``limit`` profile [m/s^2, m/s^2, m/s]
        (``kind='a_y_max'``); ``v_max`` defaults to 40 m/s, or 95 % of an
        oversteer ``vehicle``'s critical speed if lower.

    Returns
    -------
    FailureLevel

    Raises
    ------
    OptionError
        An unknown ``kind``, ``law`` or ``feedback``.
    ManeuverError
        Levels that are not finite, > 0 and increasing (or speeds at or above
        the critical speed of an oversteer ``vehicle``), or a bad ``tolerance``.

    Notes
    -----
    Every run skips the nominal road check (it is the prediction compared
    with). The prediction is the highest level at which the check passes on
    the controller's model, by bisection to ``tolerance``: at a constant speed
    this is about :math:`\sqrt{a_{y,max}/\max|\kappa|}` with
    :math:`a_{y,max}` = 0.5 g; along the profile it is 0.5 g itself.
    """
    check_option("kind", kind, FAILURE_KINDS)
    check_option("law", law, LAWS)
    check_option("feedback", feedback, FEEDBACKS)
    lv = np.asarray(levels, dtype=float)
    unit = "m/s" if kind == "speed" else "m/s^2"
    if lv.ndim != 1 or lv.size < 1 or not np.all(np.isfinite(lv) & (lv > 0)) \
            or np.any(np.diff(lv) <= 0):
        raise ManeuverError(f"levels must be finite, > 0 and increasing {unit}, got "
                            f"{np.asarray(levels).tolist()!r}")
    tol = check_positive("tolerance", tolerance, unit, ManeuverError)
    bound = check_positive("lane_half_width", lane_half_width, "m", ManeuverError)
    from .plant import CRITICAL_FRACTION, check_below_critical, critical_speeds

    v_c = float(critical_speeds(vehicle.params))
    if kind == "speed":
        check_below_critical(lv[-1], v_c, name="levels",
                             who=f"the controller's model {vehicle.name or '(unnamed)'}",
                             why="(the laws need its steady state)")
    if v_max is None:
        v_max = min(40.0, CRITICAL_FRACTION * v_c)
    prof = {"a_x_min": a_x_min, "a_x_max": a_x_max, "v_max": v_max}
    run = functools.partial(_level_run, vehicle, road, plant, kind, law=law,
                            feedback=feedback, dt=dt, profile_limits=prof)
    tried, errors = [], []
    failed = None
    for level in lv.tolist():
        tried.append(level)
        errors.append(run(level=level))
        if not errors[-1] <= bound:
            failed = level
            break
    on_road = [lvl for lvl, e in zip(tried, errors, strict=True) if e <= bound]
    low = on_road[-1] if on_road else None
    if failed is not None and low is not None:
        high = failed
        while high - low > tol:
            mid = 0.5 * (low + high)
            tried.append(mid)
            errors.append(run(level=mid))
            if errors[-1] <= bound:
                low = mid
            else:
                high = mid
        failed = high
    order = np.argsort(tried)

    def feasible(level):
        from . import speed_profile

        v = level if kind == "speed" else speed_profile.limit(vehicle, road, a_y_max=level,
                                                              **prof)
        try:
            return check_feasibility(vehicle, road, v).feasible
        except LazyVehError:
            return False

    lo_p, hi_p = 0.0, float(lv[-1])
    if feasible(hi_p):
        predicted = hi_p
    else:
        lo_p = next((x for x in lv[::-1] if feasible(float(x))), 0.0)
        hi_p = float(lv[lv > lo_p][0]) if np.any(lv > lo_p) else hi_p
        while hi_p - lo_p > tol:
            mid = 0.5 * (lo_p + hi_p)
            lo_p, hi_p = (mid, hi_p) if feasible(mid) else (lo_p, mid)
        predicted = lo_p
    return FailureLevel(law=law, feedback=feedback, kind=kind,
                        levels=np.asarray(tried)[order],
                        max_cross_track_error=np.asarray(errors)[order],
                        lane_half_width=bound, failed_at=failed,
                        on_road_up_to=float(low) if low is not None else 0.0,
                        predicted=float(predicted))
