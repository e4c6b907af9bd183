"""Step 1 of a road-following run: the time grid and what every plant shares.

:func:`prepare_follow` checks the road once (:func:`lazyveh_ctrl.feasibility.check_feasibility`
on the controller's model) and builds a :class:`RunSetup`: the time grid
(:func:`road_timepts`), the feed-forward, the LQR gain and the closed-loop
kernel's setup, at a constant speed or along a speed profile.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .. import steering
from ..actuator import check_delay_within
from ..core import closedloop
from ..core.conventions import DT
from ..core.reprs import short_repr
from ..errors import (
    InfeasibleRoadError,
    ManeuverError,
    OptionError,
    check_memory,
    check_option,
    check_positive,
)
from ..feasibility import FeasibilityReport, check_feasibility
from ..plant import (
    below_critical,
    check_speed,
    critical_speeds,
    roll_gains_batch,
    steady_state_gains,
    steady_state_gains_batch,
    steady_state_steer,
    validated_speeds,
)
from ..roads import Road
from ..speed_profile import SpeedProfile
from ..vehicle import Vehicle
from .options import FollowOptions

#: What of follow_road takes a banked road (Road.check_flat's message).
_BANKED_RUNS = ("follow_road with the static, preview or inverse law, at a constant speed "
                "or along a speed profile: in closed loop on engines 'fast' (the kernel, "
                "linear and saturating tire plants) and 'control', in open loop on 'fast'")

__all__ = ["KINK_ACCELERATION", "RUN_SAMPLE_BYTES", "RunSetup", "prepare_follow",
           "road_timepts"]

#: Jump of a_x [m/s^2] at a speed-profile knot above which the knot's time is put on
#: the time grid of a run (:func:`road_timepts`).
KINK_ACCELERATION = 0.01
#: Peak memory of a run per output sample [bytes], once for what the plants share and
#: once per plant: tracemalloc measured 870 B (open loop) to 1,130 B (the closed-loop
#: kernel) a sample for one plant, 8.7 to 11.3 kB for 16 plants. The time grid is refused
#: before it is made when ``n_t * RUN_SAMPLE_BYTES * (1 + n_plants)`` passes the memory
#: limit (:func:`lazyveh_ctrl.errors.check_memory`).
RUN_SAMPLE_BYTES = 700


def road_timepts(road: Road, v_x, dt: float = DT, shift: float = 0.0) -> np.ndarray:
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
    ResultSizeError
        A run on that grid would pass the memory limit
        (:data:`RUN_SAMPLE_BYTES`, :data:`lazyveh_ctrl.errors.MAX_BYTES`),
        checked before the grid is made.
    SpeedProfileError
        A profile that ends before the road.
    """
    dt = check_positive("dt", dt, "s", ManeuverError)
    if isinstance(v_x, SpeedProfile):
        v_x.check_covers(road)
    else:
        v_x = check_speed(v_x, single=True)
    return _timepts(road, v_x, dt, shift)


def _check_run_size(road: Road, v_x, dt: float, n_plants: int) -> None:
    """The memory rule on a run's time grid, before it is made (:data:`RUN_SAMPLE_BYTES`)."""
    t_end = float(v_x.time(road.length)) if isinstance(v_x, SpeedProfile) else road.length / v_x
    n_t = t_end / dt + 1 + 2 * road.joins.size
    check_memory(
        "the run", n_t * RUN_SAMPLE_BYTES * (1 + n_plants),
        f"{t_end:.6g} s over the {road.length:.6g} m road at steps of dt = {dt:g} s: "
        f"{n_t:.3g} samples x {RUN_SAMPLE_BYTES} B x {1 + n_plants}: the shared setup and "
        f"{n_plants} plant{'s' if n_plants > 1 else ''}",
        hint="follow a shorter road, or use a larger dt", mentions=("dt",))


def _timepts(road: Road, v_x, dt: float, shift, n_plants: int = 1,
             delay: float = 0.0) -> np.ndarray:
    """:func:`road_timepts` of a validated speed [m/s] (or a profile) and step [s].

    ``delay`` [s] (an actuator's, at a constant speed) makes the step divide it (the
    last step is shorter) and adds the join times and their shifted ones ``delay``
    later: so the delayed command's kinks fall on the grid.
    """
    _check_run_size(road, v_x, dt, n_plants)
    if isinstance(v_x, SpeedProfile):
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
        v = v_x
        t_end = road.length / v
        kinks = road.joins / v
        kinks = np.concatenate([kinks, kinks - shift]) if shift else kinks
        kinks = np.concatenate([kinks, kinks + delay]) if delay else kinks
    n = max(int(math.ceil(t_end / dt - 1e-9)), 1)
    t = np.linspace(0.0, t_end, n + 1)
    if delay:
        # a step that divides the delay: the delayed command's kinks (every sample, T_d
        # later) fall on the grid, and the kernel's delay is exact
        h = delay / math.ceil(delay / dt - 1e-9)
        t = np.append(np.arange(int(math.ceil(t_end / h - 1e-9))) * h, t_end)
    t = np.union1d(t, kinks[(kinks > 0) & (kinks < t_end)])
    keep = np.concatenate([np.diff(t) > 1e-9, [True]])
    keep[-1] = True
    t = t[keep]
    t[-1] = t_end
    return t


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
    v_x_samples : ndarray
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
    v_x_samples: np.ndarray | None = None

    def initial_errors(self, params) -> np.ndarray:
        r"""Initial path errors ``(v_y, r, e_y, e_psi, e_x)`` of plants, shape (n, 5).

        The plant's steady state of the initial road curvature
        :math:`\kappa_0` (eqs. (1.21), (1.40), from
        :func:`lazyveh_ctrl.plant.steady_state_gains_batch`; zero on a road
        that starts straight, at any speed; on a road that starts rolled by
        :math:`\phi_0` the steady turn there, with
        :func:`lazyveh_ctrl.plant.roll_gains_batch`), on the road, and :math:`e_\psi =
        -\arctan(v_y/v_x)` or 0 by ``options.initial_heading``. A plant at or
        above its critical speed has no steady state: it starts at rest on
        the road, :math:`v_y = r = 0`, heading along it.

        Parameters
        ----------
        params : array_like, shape (n, 6)
            Plant parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`).

        Returns
        -------
        ndarray, shape (n, 5)
            [m/s, rad/s, m, rad, m].

        """
        p = np.atleast_2d(np.asarray(params, dtype=float))
        v = self.v_x
        k0 = float(self.road.curvature(0.0))
        phi0 = float(self.road.roll(0.0))
        out = np.zeros((p.shape[0], 5))
        steady = below_critical(v, critical_speeds(p))  # the others start at rest
        if (k0 != 0.0 or phi0 != 0.0) and steady.any():
            speeds = np.full(int(steady.sum()), v)
            gains = steady_state_gains_batch(p[steady], speeds)
            if phi0 == 0.0:
                delta = k0 / gains[:, 4]
                out[steady, 0], out[steady, 1] = gains[:, 0] * delta, gains[:, 1] * delta
            else:  # the steady turn on the rolled road (plant.steady_state_steer)
                roll = roll_gains_batch(p[steady], speeds) * math.sin(phi0)
                delta = (k0 - roll[:, 4]) / gains[:, 4]
                out[steady, 0] = gains[:, 0] * delta + roll[:, 0]
                out[steady, 1] = gains[:, 1] * delta + roll[:, 1]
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

    def __repr__(self) -> str:
        return short_repr(self, "vehicle", "road", "v_x", "timepts", law=self.options.law,
                          feedback=self.options.feedback)


def prepare_follow(vehicle: Vehicle, road: Road, v_x, options: FollowOptions | None = None,
                   plant=None) -> RunSetup:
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
    plant : Vehicle or sequence of Vehicle, optional
        The simulated car(s): their tire gives the check's a_y limit when
        ``a_y_max`` is not given (:func:`check_feasibility`); default ``vehicle``.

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
    if road.banked:
        # what takes the road roll: the kernel (every run on engine 'fast') and the
        # python-control closed loop; the laws (steering.feedforward)
        if not opts.closed_loop and opts.engine != "fast":
            road.check_flat(f"follow_road(engine={opts.engine!r}) in open loop",
                            takes=_BANKED_RUNS)
    if isinstance(v_x, SpeedProfile):
        # its speeds were validated when it was made (SpeedProfile)
        with validated_speeds():
            return _prepare_profile(vehicle, road, v_x, opts, plant)
    v = check_speed(v_x, single=True)  # the one validation of v_x on the follow path
    with validated_speeds():
        return _prepare_constant(vehicle, road, v, opts, plant)


def _prepare_constant(vehicle: Vehicle, road: Road, v: float, opts: FollowOptions,
                      plant) -> RunSetup:
    """:func:`prepare_follow` at a constant, validated speed ``v`` [m/s]."""
    # the run's size first: the road check samples the road too, and runs with check=False
    _check_run_size(road, v, opts.dt, _n_plants(plant))
    # before the road check: its "check=False to simulate anyway" must be true
    steering.check_law_speed(vehicle, v, opts.law)
    report = check_feasibility(vehicle, road, v, plant=plant, **dataclasses.asdict(opts.limits))
    _refuse_infeasible(opts, report, vehicle, road, f"v_x = {v:g} m/s")
    act, known = _actuators(vehicle, plant, opts)
    tau = steering.preview_time(vehicle, v, opts.lag) if opts.law == "preview" else 0.0
    # the joins' times, shifted by the law's lookahead (the loop's lag the law knows)
    shift = (tau + (0.0 if known is None else known.total_lag) if opts.law == "preview"
             else (0.0 if known is None or opts.law != "inverse" else known.T_d))
    t = _timepts(road, v, opts.dt, shift, _n_plants(plant), act.T_d)
    if not act.ideal:
        check_delay_within(act, float(t[-1]))
    ff = steering.feedforward(vehicle, road, v, t, opts.law, lag=opts.lag, actuator=known)
    design = gain = eref = kernel = None
    if opts.feedback == "lqr":
        design = opts.design or steering.lqr_schedule(vehicle, bryson=opts.bryson,
                                                      actuator=known, integral=opts.integral)
        gain = design.gain(v)
    if opts.closed_loop:
        eref = ff.error_reference(vehicle)
    if opts.engine == "fast" and (opts.closed_loop or not act.ideal or road.banked):
        delta_of_s = None
        if opts.s_source == "projection":
            s_knots = np.union1d(np.linspace(0.0, road.length, 2001), road.joins)
            s_knots = np.concatenate([[-1e6], s_knots, [road.length + 1e6]])
            ahead = np.clip(s_knots + v * ff.preview_time, 0.0, road.length)
            k_knots = np.asarray(road.curvature(ahead))
            delta_of_s = (s_knots, k_knots / steering.curvature_gain(vehicle, v)
                          if not road.banked else  # the law's steer on the rolled road
                          steady_state_steer(vehicle, v, k_knots, road.roll(ahead)))
        k_e = None if gain is None else gain[:4]
        model = integral = None
        if design is not None and design.model_states:
            m = design.actuator_model()
            model = (m.A, m.B[:, 0], gain[4:4 + design.model_states])
        if design is not None and design.integral:  # the LQR's integral action
            integral = (float(gain[-1]), eref[0])
        stages = probe = None
        # the actuator, or the LQR's own model of one (a design that knows an actuator)
        staged = not act.ideal or model is not None or integral is not None
        if staged:
            # the actuator's rates and delay set the substeps too
            probe = dataclasses.replace(closedloop.actuator_stages(
                t, 1, tau_s=act.tau_s, model=model, delta_ff=ff.delta), T_d=act.T_d)
        substeps = closedloop.stable_substeps(_all_params(vehicle, plant), v, k_e, t,
                                              int(opts.substeps), actuator=probe)
        if staged:
            windup = None
            if k_e is not None and not act.linear and (
                    model is None or known == act.without_limits()):
                windup = steering.anti_windup(vehicle, v, k_e, bryson=design.bryson,
                                              tau_s=act.tau_s, T_d=act.T_d)
            stages = closedloop.actuator_stages(
                t, substeps, T_d=act.T_d, tau_s=act.tau_s, delta_max=act.delta_max,
                delta_rate_max=act.delta_rate_max, model=model, delta_ff=ff.delta,
                before=ff.command_before, windup=windup, integral=integral)
        kernel = closedloop.closed_loop_setup(
            road.pieces, v, t, ff.delta, k_e, eref, delta_of_s=delta_of_s,
            substeps=substeps, actuator=stages, roll=road.roll if road.banked else None)
    return RunSetup(vehicle=vehicle, road=road, v_x=v, options=opts, feasibility=report,
                    timepts=t, feedforward=ff, design=design, gain=gain, error_ref=eref,
                    kernel=kernel, s_ref=v * t, v_x_samples=np.full(t.size, v))


def _actuators(vehicle: Vehicle, plant, opts: FollowOptions):
    """The simulated actuator (one for every plant) and the one the laws know (or None).

    The run's ``options.actuator``, else the plants' own (which must agree) and the
    controller model's; the laws know it with ``options.compensate`` when it has a
    delay or a lag. A non-ideal actuator runs on the fast engine; its controller
    model and the car's projected arc length do not run together.
    """
    if opts.actuator is not None:
        act = opts.actuator
    else:
        cars = [vehicle] if plant is None else [plant] if isinstance(plant, Vehicle) else [
            p for p in plant if isinstance(p, Vehicle)] or [vehicle]
        act = cars[0].actuator
        if any(c.actuator != act for c in cars[1:]):
            raise OptionError("the plants of one run share one actuator: give them the same "
                              "actuator, or the run's actuator=")
    known = opts.actuator if opts.actuator is not None else vehicle.actuator
    known = known.without_limits() if opts.compensate and (known.T_d > 0 or known.tau_s > 0) \
        else None
    if not act.ideal and (opts.engine != "control" or not opts.closed_loop):
        check_option("engine with an actuator", opts.engine, ("fast",))
    if not act.ideal and opts.engine == "control" and known is not None:
        check_option("compensate with an actuator on engine 'control' (the LQR that knows "
                     "it carries a model of it: engine 'fast')", opts.compensate, (False,))
    if known is not None and opts.feedback == "lqr":
        check_option("s_source with a law that knows the actuator", opts.s_source, ("time",))
    return act, known


def _all_params(vehicle: Vehicle, plant) -> np.ndarray:
    """Parameters of the controller's model and of the plants, shape (n, 6)."""
    cars = [vehicle] + ([] if plant is None else [plant] if isinstance(plant, Vehicle)
                        else [p for p in plant if isinstance(p, Vehicle)])
    return np.array([c.params for c in cars])


def _n_plants(plant) -> int:
    """How many plants a run simulates (``plant`` of :func:`prepare_follow`)."""
    if plant is None or isinstance(plant, Vehicle):
        return 1
    try:
        return max(1, len(plant))
    except TypeError:  # check_feasibility says what a plant must be
        return 1


def _refuse_infeasible(opts, report, vehicle, road, where: str) -> None:
    if opts.check and not report.feasible:
        raise InfeasibleRoadError(
            f"road {road.name!r} is infeasible at {where} for vehicle "
            f"{vehicle.name or '(unnamed)'}: " + "; ".join(report.warnings)
            + " (pass check=False to simulate anyway)")


def _prepare_profile(vehicle: Vehicle, road: Road, profile: SpeedProfile,
                     opts: FollowOptions, plant) -> RunSetup:
    """:func:`prepare_follow` along a speed profile: every law on the closed-loop kernel."""
    profile.check_covers(road)
    act, known = _actuators(vehicle, plant, opts)
    _check_run_size(road, profile, opts.dt, _n_plants(plant))
    profile.check_below_critical(vehicle)
    report = check_feasibility(vehicle, road, profile, plant=plant,
                               **dataclasses.asdict(opts.limits))
    _refuse_infeasible(opts, report, vehicle, road,
                       f"the speed profile {profile.name or '(unnamed)'}")
    shift = 0.0
    lead = 0.0 if known is None else known.total_lag if opts.law == "preview" else \
        known.T_d if opts.law == "inverse" else 0.0
    if opts.law == "preview" or lead:
        # the times the law's lookahead passes a join (the loop's lag the law knows too)
        def shift(v):
            tau = steering.preview_time(vehicle, v, opts.lag) if opts.law == "preview" else 0.0
            return tau + lead
    t = _timepts(road, profile, opts.dt, shift, _n_plants(plant))
    if not act.ideal:
        check_delay_within(act, float(t[-1]))
    design = opts.design or steering.lqr_schedule(vehicle, bryson=opts.bryson, actuator=known,
                                                  integral=opts.integral) \
        if opts.feedback == "lqr" else None
    n_m = 0 if design is None else design.model_states
    model_ss = None if not n_m else design.actuator_model()
    substeps = int(opts.substeps)
    while True:
        tf = closedloop.stage_times(t, substeps)
        s_f = np.minimum(profile.arc_length(np.minimum(tf, tf[-1])), road.length)
        v_f = np.asarray(profile(s_f), dtype=float)
        # the scheduled gain at every stage: the path errors', the LQR's model of the
        # actuator's and the integral's
        full = None if design is None else design.gain(v_f)
        gains = None if full is None else full[:, :4]
        model = None if not n_m else (model_ss.A, model_ss.B[:, 0], full[:, 4:4 + n_m])
        # as many steps as the plants' fastest modes (and the actuator's lag and delay, and
        # the LQR's model of it) need (closedloop.stable_substeps)
        probe = None if act.ideal and model is None else dataclasses.replace(
            closedloop.actuator_stages(t, substeps, tau_s=act.tau_s, model=model,
                                       delta_ff=np.zeros(t.size)), T_d=act.T_d)
        need = substeps if opts.engine != "fast" else closedloop.stable_substeps(
            _all_params(vehicle, plant), v_f, gains, t, substeps, actuator=probe)
        if need == substeps:
            break
        substeps = need
    every = 2 * substeps
    gain = None if full is None else full[0]
    # the law held linearly between the output samples, as at a constant speed; the speed
    # and the scheduled gain at every stage
    ff = steering.feedforward(vehicle, road, profile, t, opts.law, lag=opts.lag,
                              substeps=substeps, actuator=known)
    eref = ff.error_reference(vehicle) if opts.closed_loop else None
    kernel = None
    if opts.engine == "fast":
        delta_of_s = None
        if opts.s_source == "projection":
            s_knots = np.union1d(np.linspace(0.0, road.length, 2001), road.joins)
            tau = 0.0
            if opts.law == "preview":
                tau = steering.preview_time(vehicle, profile(s_knots), opts.lag)
            end = float(profile.time(road.length))
            ahead = np.minimum(profile.arc_length(np.minimum(profile.time(s_knots) + tau, end)),
                               road.length)
            d_knots = (np.asarray(road.curvature(ahead))
                       / steady_state_gains(vehicle, profile(ahead), "kappa")
                       if not road.banked else  # the law's steer on the rolled road
                       steady_state_steer(vehicle, profile(ahead), road.curvature(ahead),
                                          road.roll(ahead)))
            s_knots = np.concatenate([[-1e6], s_knots, [road.length + 1e6]])
            delta_of_s = (s_knots, np.concatenate([d_knots[:1], d_knots, d_knots[-1:]]))
        # the actuator needs no speed: the same stages on this grid (whose step need not
        # divide the delay: the delayed command's kinks may fall inside a step); the LQR's
        # model of it, its integral action and its anti-windup with their gains at every
        # stage
        integral = None if design is None or not design.integral else (full[:, -1], eref[0])
        windup = None
        if gains is not None and not act.linear and (
                model is None or known == act.without_limits()):
            # the anti-windup scheduled on the speed, as the LQR's gains
            windup = steering.anti_windup(vehicle, v_f, gains, bryson=design.bryson,
                                          tau_s=act.tau_s, T_d=act.T_d)
        stages = None if act.ideal and model is None and integral is None else \
            closedloop.actuator_stages(
                t, substeps, T_d=act.T_d, tau_s=act.tau_s, delta_max=act.delta_max,
                delta_rate_max=act.delta_rate_max, model=model, delta_ff=ff.delta,
                before=ff.command_before, windup=windup, integral=integral)
        kernel = closedloop.closed_loop_setup(
            road.pieces, v_f, t, ff.delta, gains, eref, delta_of_s=delta_of_s,
            substeps=substeps, arc_length=s_f, actuator=stages,
            roll=road.roll if road.banked else None)
    return RunSetup(vehicle=vehicle, road=road, v_x=float(ff.v_x[0]), options=opts,
                    feasibility=report, timepts=t, feedforward=ff, design=design, gain=gain,
                    error_ref=eref, kernel=kernel, profile=profile, s_ref=s_f[::every],
                    v_x_samples=ff.v_x.copy())
