"""Step 3 of a road-following run: the result, its metrics and the one "left the road" rule.

:class:`FollowResult` is the :class:`control.TimeResponseData` of the run
plus its :class:`~lazyveh_ctrl.core.closedloop.FollowMetrics`;
:func:`off_road` is the rule that decides whether a car has left the road,
and :meth:`FollowResult.left_road` applies it to a run. The plot of a result
is :func:`lazyveh_ctrl.plotting.plot_road_following`, imported when
:meth:`FollowResult.plot` is called (this module does not import matplotlib).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import TYPE_CHECKING

import numpy as np

from ..core import closedloop, geometry
from ..core.closedloop import FollowMetrics
from ..core.conventions import PATH_OUTPUTS, PATH_STATES, finite_or_none
from ..core.reprs import short_repr
from ..errors import check_positive
from ..plant import path_outputs
from ..simulation import is_saturating
from ..vehicle import Vehicle

if TYPE_CHECKING:
    import control as ct

    from .. import steering
    from ..actuator import Actuator
    from ..feasibility import FeasibilityReport
    from ..roads import Road
    from ..speed_profile import SpeedProfile
    from .options import FollowOptions
    from .setup import RunSetup

__all__ = ["LANE_HALF_WIDTH", "FollowResult", "departure", "measure", "off_road"]

#: Default lane half-width [m]: a car whose cross-track error passes it has left the
#: road (half a 3.5 m lane plus a 0.25 m margin), :meth:`FollowResult.left_road`.
LANE_HALF_WIDTH = 2.0


def off_road(cross_track_error, lane_half_width: float = LANE_HALF_WIDTH) -> np.ndarray:
    r"""Whether a cross-track error is off the road: the one rule of the package.

    A car is off the road where :math:`|e| \le w` does not hold, so a
    non-finite error (nan or inf: a run that spun or diverged) is off the road.

    Parameters
    ----------
    cross_track_error : array_like
        Cross-track errors [m] (a series, or the max of each run).
    lane_half_width : float
        The bound :math:`w` [m], finite and > 0.

    Returns
    -------
    ndarray of bool
        Elementwise, the shape of ``cross_track_error``.

    Raises
    ------
    LazyVehError
        ``lane_half_width`` not finite and > 0.

    Examples
    --------
    >>> off_road([0.5, 2.5, float("nan")]).tolist()
    [False, True, True]
    """
    w = check_positive("lane_half_width", lane_half_width, "m")
    return ~(np.abs(np.asarray(cross_track_error, dtype=float)) <= w)


def departure(cross_track_error, lane_half_width: float = LANE_HALF_WIDTH):
    """The first sample of a run that is off the road (:func:`off_road`).

    Parameters
    ----------
    cross_track_error : array_like
        Cross-track errors [m] of one run, shape (n_t,), or of a batch,
        shape (n_traces, n_t).
    lane_half_width : float
        The bound [m], finite and > 0.

    Returns
    -------
    int or None, or list of them
        The sample index, None if the run stays on the road; a list with one
        entry per run for a batch.

    Examples
    --------
    >>> departure([0.5, 1.9, 2.5, 0.1]), departure([[0.1, 0.2], [0.1, float("nan")]])
    (2, [None, 1])
    """
    e = np.asarray(cross_track_error, dtype=float)
    off = np.atleast_2d(off_road(e, lane_half_width))
    first = [int(np.argmax(row)) if row.any() else None for row in off]
    return first if e.ndim == 2 else first[0]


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
        ``final_heading_error``, ``max_delta``, ``max_delta_rate`` and
        ``max_a_y`` give them with ``options.squeeze``
        applied (one value for one plant by default).
    vehicle : Vehicle
        The controller's model.
    plant : Vehicle or list of Vehicle
        The simulated car(s).
    road : Road
    v_x : float or None
        Speed [m/s]; None along a speed profile (then see ``v_x_samples``).
    options : FollowOptions
    feasibility : FeasibilityReport
    feedforward : lazyveh_ctrl.steering.FeedForward
    gain : ndarray or None
        LQR gain at ``v_x`` (:data:`lazyveh_ctrl.steering.ERROR_STATES` order;
        at the start along a profile).
    profile : SpeedProfile or None
        The speed profile driven (None at constant speed).
    actuator : Actuator or None
        The simulated steering actuator (None: the ideal one); ``delta`` is the
        wheel's steer, ``delta_cmd`` the law's command.
    actuator_limits : str
        How the steer limits of ``options.limits`` bound the run
        (:func:`lazyveh_ctrl.follow.limited_actuator`): ``'enforced'`` (the run
        reached one and ran with them in the actuator; ``feedback='mpc'``, whose
        constraints hold them: it reached one), ``'not reached'``,
        ``'off'`` (``options.actuator_limits`` False), or ``'reached, not
        enforced: ...'`` with the reason.
    mpc : MPCReport or None
        ``feedback='mpc'``: solve times, iterations, fallbacks and slack
        (:class:`lazyveh_ctrl.mpc.MPCReport`).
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
    actuator: Actuator | None = None
    actuator_limits: str = "not reached"
    mpc: object = None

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
        """Applied steer [rad] (linear between samples): the wheel's, after the actuator."""
        return self._signal("delta")

    @property
    def delta_cmd(self) -> np.ndarray:
        """The law's commanded steer [rad], before the actuator (``delta`` when it is ideal)."""
        return self._signal("delta_cmd")

    @property
    def max_delta_cmd(self):
        """Largest ``|delta_cmd|`` [rad], one per plant (squeezed as the metrics)."""
        return self._squeeze(np.max(np.abs(np.atleast_2d(self.delta_cmd)), axis=-1))

    def _time_on(self, on) -> np.ndarray:
        # the fraction of the run's time on a limit: the samples' intervals that are on it
        dt = np.diff(self.time)
        return np.sum(np.atleast_2d(on) * dt, axis=-1) / float(self.time[-1] - self.time[0])

    @property
    def time_at_delta_max(self):
        """Fraction of the run with the wheel at the actuator's angle limit [-] (0: none).

        The intervals between samples where ``|delta|`` is within 1e-9 rad of
        ``actuator.delta_max`` at both ends.
        """
        lim = None if self.actuator is None else self.actuator.delta_max
        d = np.abs(np.atleast_2d(self.delta))
        if lim is None:
            return self._squeeze(np.zeros(d.shape[0]))
        at = d >= lim - 1e-9
        return self._squeeze(self._time_on(at[:, 1:] & at[:, :-1]))

    @property
    def time_at_delta_rate_max(self):
        """Fraction of the run with the wheel at the actuator's rate limit [-] (0: none).

        The intervals between samples whose ``|d delta/dt|`` is within 0.1 % of
        ``actuator.delta_rate_max``.
        """
        lim = None if self.actuator is None else self.actuator.delta_rate_max
        d = np.atleast_2d(self.delta)
        if lim is None:
            return self._squeeze(np.zeros(d.shape[0]))
        rate = np.abs(np.diff(d, axis=-1)) / np.diff(self.time)
        return self._squeeze(self._time_on(rate >= lim * (1 - 1e-3)))

    @property
    def s(self) -> np.ndarray:
        """Projected arc length [m]."""
        return self._signal("s")

    @property
    def s_ref(self) -> np.ndarray:
        """The reference point's arc length [m]: :math:`v_x t`, or :math:`s(t)` of the profile."""
        return self._signal("s_ref")

    @property
    def v_x_samples(self) -> np.ndarray:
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

    def _squeeze(self, values: np.ndarray):
        """python-control's ``squeeze`` of one value per plant, the rule of :meth:`_metric`."""
        squeeze = self.options.squeeze
        one = squeeze is True and values.size == 1 or squeeze is None and not self.batch
        return values[0].item() if one else values

    # the road
    def left_road(self, lane_half_width: float = LANE_HALF_WIDTH):
        """Whether the car left the road: :func:`off_road` at some sample of the run.

        Parameters
        ----------
        lane_half_width : float
            The bound [m] (default :data:`LANE_HALF_WIDTH`).

        Returns
        -------
        bool or ndarray of bool
            One value for one plant, an array of shape (n_traces,) for a batch
            (``options.squeeze`` as for the metrics). A non-finite cross-track
            error counts as off the road.
        """
        off = np.atleast_2d(off_road(self.cross_track_error, lane_half_width)).any(axis=-1)
        return self._squeeze(off)

    def departure(self, lane_half_width: float = LANE_HALF_WIDTH):
        """The first sample at which the car is off the road (:func:`off_road`).

        Parameters
        ----------
        lane_half_width : float
            The bound [m] (default :data:`LANE_HALF_WIDTH`).

        Returns
        -------
        int or None, or list of them
            The sample index (into ``time``, ``s``, ``s_ref``), None if the car
            stays on the road; a list with one entry per plant for a batch.
        """
        first = departure(np.atleast_2d(self.cross_track_error), lane_half_width)
        return first if self.batch else first[0]

    def plot(self, ax=None, **kwargs):
        """Draw the run: :func:`lazyveh_ctrl.plotting.plot_road_following` of this result.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes of the map (a new figure with an error panel without it).
        **kwargs
            Further keywords of :func:`~lazyveh_ctrl.plotting.plot_road_following`.

        Returns
        -------
        PlotResult
        """
        from ..plotting.roads import plot_road_following

        return plot_road_following(self, ax=ax, **kwargs)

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
    def max_delta(self):
        """Max ``|delta|`` [rad]."""
        return self._metric("max_delta")

    @property
    def max_delta_rate(self):
        """Max ``|d delta/dt|`` of the linearly held steer [rad/s]."""
        return self._metric("max_delta_rate")

    @property
    def max_a_y(self):
        """Max ``|a_y|`` [m/s^2], eq. (1.69)."""
        return self._metric("max_a_y")

    def to_dict(self) -> dict:
        """JSON-ready summary in SI units (metrics and settings, no series).

        Metrics are numbers for one plant and lists for a batch (None where
        not finite), as :func:`lazyveh_ctrl.core.conventions.finite_or_none`.
        """
        metrics = {f.name: finite_or_none(self._metric(f.name))
                   for f in dataclasses.fields(FollowMetrics)}
        # one plant's series: the speed and the reference are the same for every plant
        speed, s_ref = (q if q.ndim == 1 else q[0] for q in (self.v_x_samples, self.s_ref))
        tau = self.feedforward.preview_time
        if np.ndim(tau):
            tau = {"min": float(np.min(tau)), "max": float(np.max(tau))}
        a_x = np.zeros(1) if self.profile is None else self.profile.acceleration(s_ref)
        return {
            "road": self.road.name, "vehicle": self.vehicle.name,
            "plant": self.plant.name if isinstance(self.plant, Vehicle)
            else [p.name for p in self.plant],
            "v_x": self.v_x,
            "speed_profile": None if self.profile is None else self.profile.name,
            "v_x_samples": {"min": float(np.min(speed)), "max": float(np.max(speed)),
                              "mean": float(self.road.length / self.duration)},
            "duration": self.duration,
            "max_longitudinal_acceleration": float(np.max(np.abs(a_x))),
            # signed: braking is the min, < 0
            "longitudinal_acceleration": {"min": float(np.min(a_x)) + 0.0,
                                          "max": float(np.max(a_x)) + 0.0},
            "law": self.law, "feedback": self.feedback or "none",
            "engine": self.engine, **metrics,
            # the LQR's integral action on the cross-track error (FollowOptions.integral)
            "integral": bool(self.options.integral or (self.options.design is not None
                                                       and self.options.design.integral)),
            "preview_time": tau,
            "gain": None if self.gain is None else self.gain.tolist(),
            "feasible": self.feasibility.feasible, "warnings": list(self.feasibility.warnings),
            "actuator": None if self.actuator is None else self.actuator.to_dict(),
            "actuator_limits": self.actuator_limits,
            "max_delta_cmd": finite_or_none(self.max_delta_cmd),
            "time_at_delta_max": finite_or_none(self.time_at_delta_max),
            "time_at_delta_rate_max": finite_or_none(self.time_at_delta_rate_max),
        }  # fmt: skip

    def __repr__(self) -> str:
        plants = len(self.plant) if isinstance(self.plant, list) else 1
        return short_repr(self, "vehicle", "road", "law", "feedback", "v_x",
                          "max_cross_track_error", "rms_cross_track_error", plants=plants)


_EXTRA_OUTPUTS = ("delta", "cross_track_error", "heading_error", "s", "s_ref", "kappa_road",
                  "v_x", "delta_cmd")


def _simulated(setup: RunSetup, plants):
    """The run's simulated actuator, None when ideal (``options.actuator``, or the plants')."""
    act = setup.options.actuator if setup.options.actuator is not None else plants[0].actuator
    return None if act.ideal else act


def measure(setup: RunSetup, plants, batch: bool, params, states, steer,
            steer_cmd=None) -> FollowResult:
    """Step 3 of a run: the plants' series measured against the road, as a :class:`FollowResult`.

    Parameters
    ----------
    setup : RunSetup
        The run's setup.
    plants : list of Vehicle
        The simulated cars.
    batch : bool
        Whether the plant was given as a sequence (multi-trace series).
    params : ndarray, shape (n, 6)
        Their parameters.
    states : ndarray, shape (n, 5, n_t)
        ``(v_y, r, X, Y, psi)`` at ``setup.timepts`` [m/s, rad/s, m, m, rad].
    steer : ndarray, shape (n, n_t)
        The applied steer [rad] (the wheel's).
    steer_cmd : ndarray, shape (n, n_t), optional
        The law's command [rad], before the actuator; default ``steer``.

    Returns
    -------
    FollowResult
    """
    import control as ct

    t, v, road = setup.timepts, setup.v_x, setup.road
    outs = path_outputs(params[:, None, :], setup.v_x_samples, steer, np.moveaxis(states, 1, 0))
    for i, p in enumerate(plants):
        if is_saturating(p):  # a_y of the tire law, (F_y1 + F_y2)/m (eq. 1.10)
            from ..nonlinear import nonlinear_path_outputs

            a_x = setup.feedforward.a_x
            outs[PATH_OUTPUTS.index("a_y"), i] = nonlinear_path_outputs(
                p.tire.model, params[i], p.tire.law_params(), setup.v_x_samples, steer[i],
                states[i], a_x, outputs=["a_y"])[0]
    s_proj, e, he = closedloop.track_errors(road.pieces, v, t, states[:, 2], states[:, 3],
                                            states[:, 4], s_ref=setup.s_ref)
    s_ref = np.broadcast_to(setup.s_ref, e.shape)
    speed = np.broadcast_to(setup.v_x_samples, e.shape)
    # the core's evaluation: a run that left the road has nan foot points, which the
    # Road's public queries refuse
    k_road = np.asarray(geometry.evaluate(road.pieces, s_proj)[3], dtype=float)
    metrics = FollowMetrics.from_series(t, e, he, steer, outs[PATH_OUTPUTS.index("a_y")])
    cmd = steer if steer_cmd is None else np.asarray(steer_cmd)
    outputs = np.concatenate([outs, np.stack([steer, e, he, s_proj, s_ref, k_road, speed,
                                              cmd])])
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
                        gain=setup.gain, profile=setup.profile, actuator=_simulated(setup, plants),
                        actuator_limits="not reached" if opts.actuator_limits else "off")
