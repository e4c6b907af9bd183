"""The entry of a road-following run: :func:`follow_road` = prepare, run, measure.

:func:`follow_road` resolves the options (:func:`~lazyveh_ctrl.follow.follow_options`),
validates the speed once and calls :func:`~lazyveh_ctrl.follow.prepare_follow`
(step 1, :mod:`lazyveh_ctrl.follow.setup`) and :func:`run_follow`, which picks one of the run
paths of :mod:`lazyveh_ctrl.follow.paths` (step 2) and measures the series
(:func:`~lazyveh_ctrl.follow.result.measure`, step 3).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from ..actuator import Actuator
from ..core import closedloop
from ..core.integrate import DIVERGENCE_BOUND, divergence_error
from ..plant import validated_speeds
from ..simulation import is_saturating
from ..vehicle import Vehicle
from .options import FollowOptions, follow_options
from .paths import run_control, run_kernel, run_open_loop, run_saturating
from .result import FollowResult, measure
from .setup import RunSetup, prepare_follow

__all__ = ["follow_road", "limited_actuator", "reaches_limits", "run_follow", "run_limits"]


def _plants(plant, vehicle) -> tuple[bool, list]:
    batch = plant is not None and not isinstance(plant, Vehicle)
    plants = list(plant) if batch else [plant or vehicle]
    if not plants or not all(isinstance(p, Vehicle) for p in plants):
        raise TypeError("plant must be a Vehicle or a non-empty sequence of Vehicle")
    return batch, plants


def run_follow(setup: RunSetup, plant: Vehicle | Sequence[Vehicle] | None = None
               ) -> FollowResult:
    """Steps 2 and 3 of :func:`follow_road`: simulate plants on a setup and measure them.

    Parameters
    ----------
    setup : RunSetup
        From :func:`~lazyveh_ctrl.follow.prepare_follow`.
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
    result = _run(setup, plant)
    limited = limited_actuator(setup, result)
    if limited is None:
        return result
    # the limits bind: the run again with them in the actuator (exactly the first run where
    # they would not have bound, so only a run that reaches one pays for it)
    opts = dataclasses.replace(setup.options, actuator=limited)
    again = prepare_follow(setup.vehicle, setup.road, setup.profile or setup.v_x, opts, plant)
    return dataclasses.replace(_run(again, plant), actuator_limits="enforced")


def run_limits(setup: RunSetup, actuator: Actuator | None = None) -> Actuator | None:
    """The simulated actuator with the run's steer limits, or None where they add none.

    The feasibility check's ``limits.delta_max`` and ``limits.delta_rate_max``
    also bound the simulated actuator (the tighter of them and its own), unless
    ``FollowOptions.actuator_limits`` is False.

    Parameters
    ----------
    setup : RunSetup
    actuator : Actuator, optional
        The simulated actuator; default the ideal one.

    Returns
    -------
    Actuator or None
        None: the limits are off, infinite, or no tighter than the actuator's own.
    """
    return _option_limits(setup.options, actuator)


def _option_limits(opts: FollowOptions, actuator: Actuator | None) -> Actuator | None:
    # run_limits on the options alone (follow_mpc builds no RunSetup)
    act = actuator or Actuator()
    finite = [x if x is not None and np.isfinite(x) else None
              for x in (opts.limits.delta_max, opts.limits.delta_rate_max)]
    limited = act.with_limits(*finite)
    if not opts.actuator_limits or limited == act:
        return None
    return limited


def _on_limits(limited: Actuator, result: FollowResult) -> bool:
    # reaches_limits on a result's wheel steer (all finite)
    d = np.atleast_2d(result.delta)
    rate = np.max(np.abs(np.diff(d, axis=-1)) / np.diff(result.time), axis=-1)
    return bool(reaches_limits(limited, np.max(np.abs(d), axis=-1), rate).any()
                and np.all(np.isfinite(d)))


def _mpc_limits(opts: FollowOptions, result: FollowResult) -> FollowResult:
    """The MPC's run says so when it sits on a steer limit.

    ``feedback='mpc'`` holds ``limits.delta_max`` and ``limits.delta_rate_max``
    (with ``FollowOptions.actuator_limits``) as hard bounds of its own
    optimisation, so its command never passes them and no second run is
    needed; a run that reaches one (:func:`reaches_limits`) carries the limited
    actuator, so that its ``time_at_delta_max`` and ``time_at_delta_rate_max``
    count the time on them, and ``actuator_limits = 'enforced'``.

    Parameters
    ----------
    opts : FollowOptions
    result : FollowResult
        The run of :func:`lazyveh_ctrl.mpc.follow_mpc`.

    Returns
    -------
    FollowResult
    """
    limited = _option_limits(opts, result.actuator)
    if limited is None or not _on_limits(limited, result):
        return result
    return dataclasses.replace(result, actuator=limited, actuator_limits="enforced")


def reaches_limits(limited: Actuator, max_delta, max_delta_rate) -> np.ndarray:
    """Which runs come within 0.1 % of a steer limit of ``limited``: the one rule.

    Parameters
    ----------
    limited : Actuator
        The actuator with the limits (:func:`run_limits`).
    max_delta, max_delta_rate : array_like, shape (n,)
        Each run's largest wheel steer [rad] and steer rate between samples [rad/s]
        (:class:`~lazyveh_ctrl.follow.FollowMetrics`).

    Returns
    -------
    ndarray of bool, shape (n,)
        False for a run that stays 0.1 % inside both (the limited actuator's
        clamps would not act: it is that run already) or whose steer is not finite.
    """
    md = np.atleast_1d(np.asarray(max_delta, dtype=float))
    mr = np.atleast_1d(np.asarray(max_delta_rate, dtype=float))
    near = np.zeros(md.shape, dtype=bool)
    if limited.delta_max is not None:
        near |= md >= limited.delta_max * 0.999
    if limited.delta_rate_max is not None:
        near |= mr >= limited.delta_rate_max * 0.999
    return near & np.isfinite(md) & np.isfinite(mr)


def limited_actuator(setup: RunSetup, result: FollowResult):
    """The actuator with the run's steer limits, if a run reaches them; None otherwise.

    The rule of "limits enforced by default" (``FollowOptions.actuator_limits``,
    :func:`run_limits`, :func:`reaches_limits`): a run whose wheel steer stays
    0.1 % inside both limits is what the limited actuator gives (their clamps
    do not act), so it is kept; one that comes closer runs again with them on
    the fast engine (elsewhere the result says why not:
    ``FollowResult.actuator_limits``). :func:`lazyveh_ctrl.sweep` applies the
    same rule to each car of its records.

    Parameters
    ----------
    setup : RunSetup
    result : FollowResult
        The run on ``setup``.

    Returns
    -------
    Actuator or None
    """
    limited = run_limits(setup, result.actuator)
    if limited is None or not _on_limits(limited, result):
        return None
    if setup.options.engine != "fast":
        object.__setattr__(result, "actuator_limits",
                           "reached, not enforced: the limited actuator runs on engine 'fast'")
        return None
    return limited


def _check_diverged(setup: RunSetup, plants, states) -> None:
    """DivergenceError where a plant's ``v_y`` or ``r`` passed the divergence bound.

    A loop that a delay or a lag destabilises grows without bound (the
    margins of :mod:`lazyveh_ctrl.margins` say when): the run stops being
    measured there, as :func:`lazyveh_ctrl.simulate` stops.
    """
    lateral = np.abs(states[:, :2, :])
    bad = ~(lateral <= DIVERGENCE_BOUND)  # nan and inf too
    if not bad.any():
        return
    hit = bad.any(axis=1)
    first = np.where(hit.any(axis=1), hit.argmax(axis=1), hit.shape[1])
    i = int(np.argmin(first))
    k = int(first[i])
    raise divergence_error(
        plants[i].name or f"plant {i}", float(setup.timepts[k]), states[i, :2, k],
        "the steering loop with the actuator is unstable (lazyveh-ctrl margins: the delay "
        "margin of its design)")


def _run(setup: RunSetup, plant) -> FollowResult:
    batch, plants = _plants(plant, setup.vehicle)
    params = np.array([p.params for p in plants])
    opts = setup.options
    with validated_speeds():  # by prepare_follow
        command = None
        if any(is_saturating(p) for p in plants):
            states, steer = run_saturating(setup, plants, params)
        elif setup.kernel is None and not opts.closed_loop:
            states, steer = run_open_loop(setup, plants, batch, params)
        elif opts.engine == "fast" and setup.kernel.actuator is not None:
            # the kernel with the actuator: the wheel's steer and the law's command
            states, steer, command = closedloop.simulate_closed_loop(
                setup.kernel, params, setup.initial_errors(params), commands=True)
            _check_diverged(setup, plants, states)
        elif opts.engine == "fast":
            states, steer = run_kernel(setup, plants, params)
        else:
            states, steer = run_control(setup, plants, params)
        return measure(setup, plants, batch, params, states, np.asarray(steer),
                       steer_cmd=command)


def follow_road(vehicle: Vehicle, road, v_x, *, plant: Vehicle | Sequence[Vehicle] | None = None,
                options: FollowOptions | None = None, **overrides) -> FollowResult:
    r"""Drive a plant along a road, at a constant speed or along a speed profile.

    :func:`~lazyveh_ctrl.follow.prepare_follow` then :func:`run_follow`. The
    options and their defaults are those of :class:`FollowOptions`; give them
    as ``options``, as keywords, or both, each option once
    (:func:`~lazyveh_ctrl.follow.follow_options`).

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model: the feed-forward and the LQR gains use it.
    road : Road
        The road.
    v_x : float or SpeedProfile
        Constant speed [m/s], or the speed along the road (see the
        conventions of :mod:`lazyveh_ctrl.follow`).
    plant : Vehicle or sequence of Vehicle, optional
        The simulated car(s); default ``vehicle``. A sequence runs as one
        vectorised batch (plants with a saturating tire in one batch per tire law).
    options : FollowOptions, optional
        The options as one value.
    **overrides
        Options as keywords: the fields of :class:`FollowOptions` (``law``,
        ``feedback``, ``engine``, ``check``, ``dt``, ``lag``, ``s_source``,
        ``initial_heading``, ``design``, ``bryson``, ``limits``, ``mpc``,
        ``substeps``, ``solve_ivp_kwargs``, ``squeeze``) and ``a_y_max``,
        ``delta_max``, ``delta_rate_max`` [m/s^2, rad, rad/s] for the fields
        of its ``limits`` (``a_y_max`` by default the plant's tire's:
        :func:`lazyveh_ctrl.feasibility.a_y_limit`).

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
        An option outside its allowed set or options that do not run together
        (:class:`FollowOptions`), or a keyword that conflicts with ``options``
        (the message names the keyword).
    TypeError
        An unknown keyword.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle, roads
    >>> car = Vehicle.from_preset("chapter")
    >>> res = follow_road(car, roads.chapter_road_2(), 22.0, law="inverse")
    >>> bool(res.max_cross_track_error < 0.05), res.left_road()
    (True, False)
    """
    opts = follow_options(options, **overrides)
    if opts.feedback == "mpc":  # its own discrete-time loop (the kernel hosts no optimiser)
        from ..mpc import follow_mpc

        return _mpc_limits(opts, follow_mpc(vehicle, road, v_x, opts, plant))
    return run_follow(prepare_follow(vehicle, road, v_x, opts, plant), plant)
