r"""Road following: feed-forward laws, feedback and a mismatched plant.

:func:`follow_road` checks the road first
(:func:`lazyveh_ctrl.feasibility.check_feasibility`), then drives a plant
along the road with one of the laws of :mod:`lazyveh_ctrl.steering`,
optionally with LQR feedback on the path errors, and measures how far it
leaves the road. It runs in three steps, each public for callers that run
many plants on one setup (:func:`lazyveh_ctrl.sweep` does), each in its own
module of this package:

0. :mod:`~lazyveh_ctrl.follow.options`: :class:`FollowOptions`, the one home
   of the options and their defaults, and :func:`follow_options`, which
   resolves ``options=`` and keyword overrides (each option given once);
1. :mod:`~lazyveh_ctrl.follow.setup`: :func:`prepare_follow` checks the road
   and builds what every plant shares (:class:`RunSetup`: the time grid of
   :func:`road_timepts`, the feed-forward, the LQR gain, the closed-loop
   kernel's setup);
2. :mod:`~lazyveh_ctrl.follow.paths`: the four ways to simulate plants on it,
   chosen by :func:`run_follow` (:mod:`~lazyveh_ctrl.follow.run`, with
   :func:`follow_road`): open loop through :func:`lazyveh_ctrl.simulate`,
   closed loop through the RK4 kernel of :mod:`lazyveh_ctrl.core.closedloop`
   (``engine="fast"``) or :func:`control.input_output_response` on
   :func:`lazyveh_ctrl.steering.closed_loop_system` (``engine="control"``),
   and plants with a saturating tire on the kernel;
3. :mod:`~lazyveh_ctrl.follow.result`: the trajectories measured against the
   road into a :class:`FollowResult` (the :class:`control.TimeResponseData`
   and the :class:`FollowMetrics`), with :meth:`FollowResult.left_road`, the
   one "left the road" rule (:func:`off_road`, :func:`departure`,
   :data:`LANE_HALF_WIDTH`), and
   :meth:`FollowResult.plot`.

The study of where a law stops following, :func:`lazyveh_ctrl.failure.failure_level`,
lives with the other studies.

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
  nearest road point (left positive) within 30 m of :math:`s = v_x t` (the
  window of :meth:`lazyveh_ctrl.roads.Road.project`, solved by Newton steps
  from :math:`v_x t` where convexity proves the root the window's nearest
  point, else exactly, :func:`lazyveh_ctrl.core.closedloop.track_errors`; a
  car far off the road can have its nearest point at the window's end, and
  its error is the distance to it); heading error is :math:`\psi - \theta`
  there, which includes the side slip.
"""

from ..core.closedloop import FollowMetrics
from ..feasibility import Limits
from .options import INITIAL_HEADINGS, LIMIT_KEYWORDS, S_SOURCES, FollowOptions, follow_options
from .result import LANE_HALF_WIDTH, FollowResult, departure, off_road
from .run import follow_road, limited_actuator, run_follow
from .setup import KINK_ACCELERATION, RunSetup, prepare_follow, road_timepts

__all__ = [
    "INITIAL_HEADINGS",
    "KINK_ACCELERATION",
    "LANE_HALF_WIDTH",
    "LIMIT_KEYWORDS",
    "S_SOURCES",
    "FollowMetrics",
    "FollowOptions",
    "FollowResult",
    "Limits",
    "RunSetup",
    "departure",
    "follow_options",
    "follow_road",
    "limited_actuator",
    "off_road",
    "prepare_follow",
    "road_timepts",
    "run_follow",
]

#: Names that moved to :mod:`lazyveh_ctrl.failure` (the studies); still found here, with a
#: DeprecationWarning, so that ``lazyveh_ctrl.follow.failure_level`` keeps working.
_MOVED = {"failure_level": "lazyveh_ctrl.failure", "FailureLevel": "lazyveh_ctrl.failure",
          "FAILURE_KINDS": "lazyveh_ctrl.failure"}


def __getattr__(name: str):
    if name in _MOVED:
        import importlib
        import warnings

        warnings.warn(f"lazyveh_ctrl.follow.{name} moved to {_MOVED[name]}.{name}",
                      DeprecationWarning, stacklevel=2)
        # looked up at run time: the study sits a layer above this package
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
