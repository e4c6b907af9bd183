"""The options of a road-following run: :class:`FollowOptions`, the one home of the defaults.

:func:`follow_options` resolves ``options=`` and keyword overrides into one
:class:`FollowOptions` (the rule of :func:`lazyveh_ctrl.follow_road` and
:func:`lazyveh_ctrl.sweep`): each option is given once.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from .. import steering
from ..actuator import Actuator
from ..core.conventions import DT, ENGINES, FEEDBACKS, LAWS
from ..errors import ManeuverError, OptionError, check_option, check_positive
from ..feasibility import Limits

__all__ = ["INITIAL_HEADINGS", "LIMIT_KEYWORDS", "S_SOURCES", "FollowOptions", "follow_options"]

#: How the car starts (:mod:`lazyveh_ctrl.follow`): velocity or body axis along the road.
INITIAL_HEADINGS = ("course", "body")
#: Arc length the static and preview laws read the road at: ``v_x t`` or the car's own.
S_SOURCES = ("time", "projection")

@dataclasses.dataclass(frozen=True)
class FollowOptions:
    r"""How :func:`~lazyveh_ctrl.follow_road` drives and measures: every option and its default.

    Attributes
    ----------
    law : {'static', 'preview', 'inverse'}
        Feed-forward law (:mod:`lazyveh_ctrl.steering`); ``'static'`` is the
        chapter's :math:`\delta = \kappa(s)/S_\kappa(v_x)`, eq. (1.40).
    feedback : {None, 'lqr', 'mpc'}
        Add gain-scheduled LQR feedback on the path errors, or the constrained
        MPC of :mod:`lazyveh_ctrl.mpc` (one linear plant, at a constant speed or
        along a profile, on the MPC's own discrete-time loop; ``engine='fast'`` only).
    engine : {'fast', 'control', 'scipy'}
        Open loop: the engine of :func:`lazyveh_ctrl.simulate`. Closed loop
        (``feedback='lqr'`` or ``s_source='projection'``): ``'fast'`` is the
        RK4 kernel :func:`lazyveh_ctrl.core.closedloop.simulate_closed_loop`,
        ``'control'`` is :func:`control.input_output_response` on
        :func:`lazyveh_ctrl.steering.closed_loop_system` (``feedback='lqr'``
        and ``s_source='time'`` only).
    check : bool
        Refuse infeasible roads and speeds
        (:func:`~lazyveh_ctrl.feasibility.check_feasibility` on the controller's model).
    dt : float
        Output step [s]; join times are added to the grid.
    lag : {'path', 'yaw'}
        Preview lag, see :func:`lazyveh_ctrl.steering.preview_time`.
    s_source : {'time', 'projection'}
        Arc length the static and preview laws read the curvature at:
        :math:`v_x t` (the chapter) or the car's own projected arc length
        (then the law depends on the state and runs closed loop).
    initial_heading : {'course', 'body'}
        See :mod:`lazyveh_ctrl.follow`.
    design : LQRDesign or None
        Gain schedule; default :func:`lazyveh_ctrl.steering.lqr_schedule` of
        the controller's model with ``bryson``.
    bryson : dict or None
        Bryson's-rule bounds of the LQR (``bryson=`` of
        :func:`lazyveh_ctrl.steering.lqr_gain`).
    limits : Limits
        Limits of the feasibility check (``a_y_max``, ``delta_max``,
        ``delta_rate_max`` [m/s^2, rad, rad/s]; their defaults are those of
        :class:`~lazyveh_ctrl.feasibility.Limits`).
    substeps : int
        RK4 steps per output step (closed loop, fast engine), at least: a
        stiffer plant gets as many as its fastest mode needs
        (:func:`lazyveh_ctrl.core.closedloop.stable_substeps`).
    solve_ivp_kwargs : dict or None
        Options of the ``'control'`` and ``'scipy'`` engines (default DOP853,
        ``rtol=1e-10, atol=1e-10`` closed loop).
    squeeze : bool or None
        python-control's ``squeeze`` for the metrics of :class:`FollowResult`:
        ``None`` gives one value for one plant and arrays for a sequence,
        ``True`` one value whenever there is one plant, ``False`` arrays always.
    actuator : Actuator or None
        The steering actuator of the run (:class:`~lazyveh_ctrl.actuator.Actuator`:
        delay, lag, limits between the law's command and the wheel), for the
        plants and, with ``compensate``, known to the laws; None: each car's
        own (``plant.actuator`` simulated, ``vehicle.actuator`` known). It
        runs on the fast engine (at a constant speed the delay exact on the
        grid; along a speed profile the laws that know it and the LQR's
        anti-windup scheduled on the speed), or
        closed loop on ``engine='control'`` with ``compensate=False``
        (:func:`lazyveh_ctrl.actuator.actuator_system` in
        :func:`lazyveh_ctrl.steering.closed_loop_system`, the delay as a Pade
        approximant).
    compensate : bool
        The laws know the actuator's delay and lag: the preview law looks ahead
        by them too, the inverse law is shifted by :math:`T_d` and through the
        lag, the LQR is designed on the plant with the actuator
        (:func:`lazyveh_ctrl.steering.feedforward`,
        :func:`lazyveh_ctrl.steering.lqr_schedule`); False: the laws of the
        ideal actuator.
    mpc : MPCOptions or None
        Settings of ``feedback='mpc'`` (:class:`lazyveh_ctrl.mpc.MPCOptions`;
        None: its defaults).
    actuator_limits : bool
        The steer limits of ``limits`` (``delta_max``, ``delta_rate_max``) also
        bound the simulated actuator (the tighter of them and its own), not
        only the feasibility check: a run that reaches one runs again with the
        limits in its actuator (:func:`lazyveh_ctrl.follow.limited_actuator`;
        ``feedback='mpc'`` holds them as hard bounds of its optimisation).
        False: the actuator's own limits only (the ideal one has none).
    integral : bool
        The default LQR design has integral action on the cross-track error
        (:func:`lazyveh_ctrl.steering.lqr_schedule` ``integral=True``: the
        state :math:`\int e_y\,dt`, which removes the steady offset a model
        error leaves on an arc), on ``engine='fast'`` (along a speed profile
        its gain scheduled on the speed);
        ``feedback='lqr'`` only. A ``design`` given carries its own: with
        ``integral=True`` it must have integral action.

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
    dt: float = DT
    lag: str = "path"
    s_source: str = "time"
    initial_heading: str = "course"
    design: steering.LQRDesign | None = None
    bryson: Mapping | None = None
    limits: Limits = Limits()
    substeps: int = 2
    solve_ivp_kwargs: Mapping | None = None
    squeeze: bool | None = None
    actuator: Actuator | None = None
    compensate: bool = True
    actuator_limits: bool = True
    mpc: object = None
    integral: bool = False

    def __post_init__(self):
        check_option("law", self.law, LAWS)
        check_option("feedback", self.feedback, FEEDBACKS + ("mpc",))
        if self.mpc is not None:
            check_option("feedback with mpc options", self.feedback, ("mpc",))
        if self.feedback == "mpc":
            check_option("engine with feedback 'mpc'", self.engine, ("fast",))
            check_option("s_source with feedback 'mpc'", self.s_source, ("time",))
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
        if self.actuator is not None and not isinstance(self.actuator, Actuator):
            raise TypeError(f"actuator must be an Actuator or None, got "
                            f"{type(self.actuator).__name__}")
        if not isinstance(self.compensate, bool):
            raise TypeError(f"compensate must be a bool, got {self.compensate!r}")
        if not isinstance(self.actuator_limits, bool):
            raise TypeError(f"actuator_limits must be a bool, got {self.actuator_limits!r}")
        if not isinstance(self.integral, bool):
            raise TypeError(f"integral must be a bool, got {self.integral!r}")
        if self.integral and self.feedback != "lqr":
            raise OptionError(f"integral needs feedback 'lqr' (integral action is the LQR's, "
                              f"on the cross-track error), got feedback {self.feedback!r}",
                              argument="integral", mentions=("feedback",))
        if self.integral and self.design is not None and not self.design.integral:
            raise OptionError("integral=True with a design without integral action: give "
                              "design=lqr_schedule(..., integral=True), or no design",
                              argument="integral", mentions=("design",))
        if not isinstance(self.limits, Limits):
            raise TypeError(f"limits must be a Limits, got {type(self.limits).__name__}")
        object.__setattr__(self, "dt", check_positive("dt", self.dt, "s", ManeuverError))
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, int | np.integer):
            raise TypeError(f"substeps must be an int, got {self.substeps!r}")
        if self.substeps < 1:
            raise ManeuverError(f"substeps must be >= 1, got {self.substeps}")
        if self.bryson is not None:
            steering.check_bryson(self.bryson)
            object.__setattr__(self, "bryson", dict(self.bryson))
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


#: Keywords of :func:`follow_options` for the fields of :attr:`FollowOptions.limits`.
LIMIT_KEYWORDS = tuple(f.name for f in dataclasses.fields(Limits))


def _agree(keyword: str, value, where: str, given) -> None:
    """Refuse a keyword that gives an option a value other than the one already given."""
    if value is given:
        return
    try:
        same = bool(value == given)
    except (TypeError, ValueError):  # arrays, designs: only the same object agrees
        same = False
    if not same:
        raise OptionError(f"follow option {keyword} = {value!r} conflicts with {where} = "
                          f"{given!r}: give each option once, in options= or as a keyword")


def follow_options(options: FollowOptions | None = None, **overrides) -> FollowOptions:
    """The :class:`FollowOptions` of ``options`` and keyword overrides, each option given once.

    Parameters
    ----------
    options : FollowOptions, optional
        Options given as one value; default ``FollowOptions()`` updated by
        the keywords.
    **overrides
        Fields of :class:`FollowOptions` (``law, feedback, engine, check, dt,
        lag, s_source, initial_heading, design, bryson, limits, substeps,
        solve_ivp_kwargs, squeeze, actuator, compensate, actuator_limits, mpc,
        integral``) and,
        for the fields of its ``limits``,
        ``a_y_max, delta_max, delta_rate_max`` (:data:`LIMIT_KEYWORDS`,
        [m/s^2, rad, rad/s]).

    Returns
    -------
    FollowOptions
        ``options`` itself when given (every keyword must then agree with
        it), else a new one.

    Raises
    ------
    OptionError
        A keyword whose value differs from the one in ``options`` (or a limit
        keyword that differs from ``limits``), naming the keyword; and the
        errors of :class:`FollowOptions`.
    TypeError
        An unknown keyword, or ``options`` that is not a :class:`FollowOptions`.

    Examples
    --------
    >>> follow_options(law="preview", a_y_max=3.0).limits.a_y_max
    3.0
    >>> opts = FollowOptions(law="inverse")
    >>> follow_options(opts, law="inverse") is opts
    True
    """
    fields = tuple(f.name for f in dataclasses.fields(FollowOptions))
    unknown = sorted(set(overrides) - set(fields) - set(LIMIT_KEYWORDS))
    if unknown:
        raise TypeError(f"unknown follow option(s) {unknown}; allowed: "
                        f"{', '.join(fields + LIMIT_KEYWORDS)}")
    given = {k: val for k, val in overrides.items() if k in fields}
    limit_kw = {k: val for k, val in overrides.items() if k in LIMIT_KEYWORDS}
    if options is not None:
        if not isinstance(options, FollowOptions):
            raise TypeError(f"options must be a FollowOptions, got {type(options).__name__}")
        for k, val in given.items():
            _agree(k, val, f"options.{k}", getattr(options, k))
        for k, val in limit_kw.items():
            _agree(k, val, f"options.limits.{k}", getattr(options.limits, k))
        return options
    if limit_kw:
        if "limits" not in given:
            given["limits"] = Limits(**limit_kw)
        elif isinstance(given["limits"], Limits):  # else FollowOptions refuses its type
            for k, val in limit_kw.items():
                _agree(k, val, f"limits.{k}", getattr(given["limits"], k))
    return FollowOptions(**given)
