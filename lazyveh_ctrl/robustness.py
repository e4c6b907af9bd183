r"""Robustness studies: parameter grids and seeded Monte Carlo over many cars.

:func:`sweep` varies the physical fields of a nominal :class:`Vehicle` over a
full-factorial grid or a seeded Monte Carlo spread, runs a study on every
varied car, and returns a table of metrics (:class:`SweepResult`). This
module only drives: it draws the cars, splits them into chunks, runs the
chunks (serially or on an executor) and gathers the records; the studies are
the toolbox's own functions.

Studies
-------
``"follow"``
    :func:`lazyveh_ctrl.follow_road` with the varied cars as the plant and
    the nominal car as the controller's model (model mismatch). The run is
    prepared once, in the calling process, by
    :func:`lazyveh_ctrl.follow.prepare_follow` (the road check, the grid, the
    feed-forward, the LQR schedule). The closed loop on the fast engine then
    runs every chunk through the metrics-only mode of the closed-loop kernel,
    :func:`lazyveh_ctrl.core.closedloop.closed_loop_metrics`: no time series
    are kept, so memory does not grow with the number of cars. With
    ``backend="kernel"`` an open loop at a constant speed runs there too, on
    the same kernel with zero feedback gain
    (:func:`lazyveh_ctrl.follow.paths.open_loop_kernel`, built once for all
    the cars). A car with a saturating tire runs the same kernels with its
    tire law for eq. (1.14) and its :math:`a_y` (eq. 1.10)
    (:func:`lazyveh_ctrl.follow.paths.saturating_metrics`). The steer limits
    bound the simulated actuator as in ``follow_road`` (``actuator_limits``):
    the cars whose steer reaches one run again, in the same mode, on the run
    prepared with the limits in its actuator, and ``SweepResult.limited`` lists
    them. Every other case
    (``backend="auto"`` in open loop at a constant speed, ``engine="control"``
    or ``"scipy"``, ``backend="follow_road"``)
    runs :func:`lazyveh_ctrl.follow.run_follow` on the chunk, as one batch.
``"simulate"``
    :func:`lazyveh_ctrl.simulate` of one maneuver on all cars at once (a
    light result: the outputs the metrics need only).
callable
    ``study(vehicles, **study_kwargs)`` on a list of cars, returning one
    mapping of metrics per car (or a mapping of metric name to a sequence
    with one value per car). With a process or cluster executor it must be
    picklable (a module-level function).

Random numbers
--------------
The Monte Carlo draws ``u = numpy.random.default_rng(seed).uniform(-1, 1,
size=(n, n_fields))`` once, in the parent, before chunking (fields in the
order given), and sets each field to ``nominal * (1 + spread * u)``. The cars
and therefore the records depend on ``seed`` only, not on the executor or the
chunk size: the kernel computes each car with the same operations whatever
batch it is in.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor

import numpy as np

from .core.accel import DEFAULT_KERNEL, check_kernel
from .core.conventions import PARAMETER_UNITS
from .core.reprs import short_repr
from .errors import (
    DivergenceError,
    LazyVehWarning,
    OptionError,
    SweepDefinitionError,
    check_memory,
    check_option,
)
from .vehicle import Vehicle

__all__ = ["BACKENDS", "FOLLOW_METRICS", "RECORD_ENTRY_BYTES", "SIMULATE_METRICS",
           "SweepDefinitionError", "SweepResult", "sweep"]

#: Metrics of the ``"follow"`` study, the fields of
#: :class:`lazyveh_ctrl.core.closedloop.FollowMetrics` (SI units: m, m, rad, rad, rad/s, m/s^2).
FOLLOW_METRICS = ("max_cross_track_error", "rms_cross_track_error", "final_heading_error",
                  "max_delta", "max_delta_rate", "max_a_y")
#: Metrics of the ``"simulate"`` study (SI units).
SIMULATE_METRICS = ("max_a_y", "max_yaw_rate", "max_side_slip",
                    "final_X", "final_Y", "final_psi", "max_qss_error_a_y",
                    "max_qss_error_r")
_STUDIES = ("follow", "simulate")
#: How the ``"follow"`` study runs (see :func:`sweep`).
BACKENDS = ("auto", "kernel", "follow_road")
_DEFAULT_CHUNK = 2500
#: Memory of one entry of a car's record [bytes]: tracemalloc measured 350 B a car for
#: records of 2 fields and 2 metrics. A sweep is refused before any car is drawn when
#: ``n_cars * RECORD_ENTRY_BYTES * (fields + metrics)`` passes the memory limit.
RECORD_ENTRY_BYTES = 90
_SIMULATE_KWARGS = {"maneuver", "timepts", "engine", "solve_ivp_kwargs"}


@dataclasses.dataclass(frozen=True)
class SweepResult(Sequence):
    """Table of a sweep: one record per car (see :func:`sweep`).

    A read-only sequence of the records (``len(res)``, ``res[0]``,
    ``for rec in res``); :meth:`column` gives one field over all cars.

    Attributes
    ----------
    records : list of dict
        The varied fields (SI units) and the metrics of each car, in order.
    parameters : tuple of str
        The varied fields.
    metrics : tuple of str
        The metric names.
    seed : int or None
        The Monte Carlo seed (``None`` for a grid).
    summary : dict
        ``{metric: {"mean", "std", "p95", "max", "min"}}`` over the cars
        (nan values ignored).
    failures : dict
        ``{index: reason}`` of the cars whose study could not run (a
        ``'simulate'`` car that diverged: its metrics are nan); empty if all ran.
    limited : tuple of int
        The indices of the ``'follow'`` cars whose run reached a steer limit
        (``limits.delta_max``, ``limits.delta_rate_max``) and whose record is
        that of the run with the limits in the actuator, as
        :func:`lazyveh_ctrl.follow_road` enforces them by default
        (``actuator_limits=False``: none).
    """

    records: list
    parameters: tuple
    metrics: tuple
    seed: int | None
    summary: dict
    failures: dict = dataclasses.field(default_factory=dict)
    limited: tuple = ()

    def __len__(self) -> int:
        return len(self.records)

    def __getitem__(self, index):
        return self.records[index]

    def __iter__(self):
        return iter(self.records)

    def column(self, name: str) -> np.ndarray:
        """One field or metric over all cars, as an array."""
        if name not in self.parameters and name not in self.metrics:
            raise KeyError(f"no column {name!r}; have {', '.join(self.parameters + self.metrics)}")
        return np.array([rec[name] for rec in self.records], dtype=float)

    def to_pandas(self):
        """The records as a :class:`pandas.DataFrame` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("SweepResult.to_pandas needs pandas: pip install pandas; "
                              "SweepResult.records is the same table as a list of dicts"
                              ) from None
        return pd.DataFrame.from_records(self.records,
                                         columns=list(self.parameters) + list(self.metrics))

    def __repr__(self) -> str:
        return short_repr(self, "parameters", "metrics", "seed", "summary", n=len(self),
                          failed=len(self.failures), limited=len(self.limited))


def _summary(columns: dict) -> dict:
    out = {}
    for name, col in columns.items():
        c = np.asarray(col, dtype=float)
        c = c[np.isfinite(c)]
        if c.size == 0:
            out[name] = dict.fromkeys(("mean", "std", "p95", "max", "min"), math.nan)
            continue
        out[name] = {"mean": float(np.mean(c)), "std": float(np.std(c)),
                     "p95": float(np.percentile(c, 95)), "max": float(np.max(c)),
                     "min": float(np.min(c))}
    return out


# -- parameter sets -------------------------------------------------------------------

def _check_fields(mapping, what: str) -> list[str]:
    if not isinstance(mapping, Mapping) or not mapping:
        raise SweepDefinitionError(f"{what} must be a non-empty dict of Vehicle field -> "
                                   f"values, got {mapping!r}")
    unknown = [k for k in mapping if k not in PARAMETER_UNITS]
    if unknown:
        raise SweepDefinitionError(f"unknown parameter field(s) {unknown} in {what}; allowed: "
                                   f"{', '.join(PARAMETER_UNITS)}")
    return list(mapping)


def _check_sweep_size(n_cars: int, n_fields: int, study) -> None:
    """The memory rule on a sweep's records, before any car is drawn."""
    n_metrics = {"follow": len(FOLLOW_METRICS)}.get(study, len(SIMULATE_METRICS))
    entries = n_fields + n_metrics
    check_memory("the sweep", float(n_cars) * RECORD_ENTRY_BYTES * entries,
                 f"{n_cars:.3g} cars x {entries} record entries x {RECORD_ENTRY_BYTES} B",
                 hint="sweep fewer cars, or in parts")


def _grid_values(grid, study=None) -> tuple[list[str], np.ndarray]:
    fields = _check_fields(grid, "grid")
    axes = []
    for f in fields:
        try:
            vals = np.atleast_1d(np.asarray(grid[f], dtype=float))
        except (TypeError, ValueError):
            raise SweepDefinitionError(f"grid[{f!r}] must be numbers in {PARAMETER_UNITS[f]}, "
                                       f"got {grid[f]!r}") from None
        if vals.ndim != 1 or vals.size == 0 or not np.all(np.isfinite(vals)) \
                or np.any(vals <= 0):
            raise SweepDefinitionError(f"grid[{f!r}] must be a non-empty 1-D sequence of "
                                       f"finite values > 0 {PARAMETER_UNITS[f]}, got {grid[f]!r}")
        axes.append(vals)
    _check_sweep_size(math.prod(a.size for a in axes), len(fields), study)
    return fields, np.array(list(itertools.product(*axes)), dtype=float)


def _spread_values(vehicle, spread, n, seed, study=None) -> tuple[list[str], np.ndarray]:
    fields = _check_fields(spread, "spread")
    widths = []
    for f in fields:
        w = spread[f]
        if isinstance(w, bool) or not isinstance(w, int | float | np.floating | np.integer) \
                or not math.isfinite(w) or not 0 <= w < 1:
            raise SweepDefinitionError(f"spread[{f!r}] must be a relative half-width in "
                                       f"[0, 1) (e.g. 0.2 for +-20 %), got {w!r}")
        widths.append(float(w))
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise SweepDefinitionError(f"n must be an int >= 1 (number of Monte Carlo cars), "
                                   f"got {n!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)
                             or seed < 0):
        raise SweepDefinitionError(f"seed must be None or an int >= 0, got {seed!r}")
    _check_sweep_size(int(n), len(fields), study)
    u = np.random.default_rng(seed).uniform(-1.0, 1.0, size=(int(n), len(fields)))
    nominal = np.array([getattr(vehicle, f) for f in fields])
    return fields, nominal * (1.0 + np.array(widths) * u)


def _cars(vehicle: Vehicle, fields, values) -> list[Vehicle]:
    name = vehicle.name or "vehicle"
    return [vehicle.replace(name=f"{name} #{i}", **dict(zip(fields, map(float, row),
                                                               strict=True)))
            for i, row in enumerate(values)]


# -- the follow study -----------------------------------------------------------------

def _follow_setup(vehicle, study_kwargs):
    """The run every chunk shares, prepared once (follow.prepare_follow)."""
    from . import follow

    kw = dict(study_kwargs)
    missing = [k for k in ("road", "v_x") if k not in kw]
    if missing:
        raise TypeError(f"sweep('follow', ...) needs the keyword argument(s) {missing}")
    road, v_x = kw.pop("road"), kw.pop("v_x")
    options = follow.follow_options(kw.pop("options", None), **kw)
    if options.feedback == "mpc":  # each car its own MPC run (mpc.MPCRun)
        from .mpc import MPCRun

        return MPCRun(vehicle, road, v_x, options)
    return follow.prepare_follow(vehicle, road, v_x, options)


def _follow_kernel(setup, backend, params):
    """The kernel a sweep's chunks run in metrics-only mode, or None (:func:`run_follow`).

    The run's own kernel (a closed loop, or a speed profile, on the fast engine), or
    at a constant speed in open loop on the fast engine the zero-gain kernel of all
    the sweep's cars (:func:`lazyveh_ctrl.follow.paths.open_loop_kernel`), built once;
    with ``backend='auto'`` an open loop at a constant speed takes ``run_follow``.
    A car with a saturating tire runs on the same kernels, with its tire law.
    """
    from .follow.paths import open_loop_kernel

    if backend == "follow_road":
        return None
    if setup.options.feedback == "mpc" and backend == "kernel":
        raise SweepDefinitionError("backend='kernel' cannot host the MPC's optimiser; got "
                                   "feedback='mpc' (use backend='auto' or 'follow_road')")
    if setup.options.engine != "fast":
        if backend == "kernel":
            raise SweepDefinitionError(
                f"backend='kernel' runs the fast engine; got engine={setup.options.engine!r} "
                "(use engine='fast', or backend='auto' or 'follow_road' for that engine)")
        return None
    if setup.kernel is not None:
        return setup.kernel
    if backend == "kernel":  # open loop, constant speed
        return open_loop_kernel(setup, np.vstack([setup.vehicle.params[None], params]))
    return None


class _Limited:
    """The run with the steer limits in its actuator, prepared when a chunk first needs it.

    Most sweeps never reach a limit: the run is prepared (``prepare_follow``) only for a
    chunk with a car on one, once per process (serially once for all the chunks).
    """

    def __init__(self, setup, actuator):
        self.setup, self.actuator, self._again = setup, actuator, None

    def again(self):
        import dataclasses

        from . import follow

        if self._again is None:
            s = self.setup
            self._again = follow.prepare_follow(
                s.vehicle, s.road, s.profile or s.v_x,
                dataclasses.replace(s.options, actuator=self.actuator))
        return self._again

    def __getstate__(self):  # a chunk in another process prepares its own
        return {"setup": self.setup, "actuator": self.actuator, "_again": None}


def _follow_limited(setup, kernel):
    """The limited run of the kernel's chunks (:class:`_Limited`); None where none applies.

    The chunks run again on it the cars that reach a limit
    (:func:`lazyveh_ctrl.follow.run.run_limits`, the rule of
    :func:`lazyveh_ctrl.follow.limited_actuator`). A chunk that takes ``run_follow``
    enforces the limits there.
    """
    from .follow.run import run_limits

    if kernel is None:
        return None
    opts = setup.options
    act = opts.actuator if opts.actuator is not None else setup.vehicle.actuator
    limited = run_limits(setup, act)
    return None if limited is None else _Limited(setup, limited)


def _follow_metrics(setup, kernel, params, compiled=DEFAULT_KERNEL):
    """The kernel's metrics of plants (rows ``params``), linear or with the car's tire.

    ``compiled``: the implementation of the linear plant's kernel (``kernel=`` of
    :func:`sweep`, :mod:`lazyveh_ctrl.core.accel`).
    """
    from .core.closedloop import closed_loop_metrics
    from .follow.paths import saturating_metrics
    from .simulation import is_saturating

    base = setup.vehicle
    if is_saturating(base):
        # every plant keeps the car's saturating tire: the kernel with its tire law
        plants = [base.replace(**dict(zip(PARAMETER_UNITS, map(float, row), strict=True)))
                  for row in params]
        return saturating_metrics(setup, kernel, plants, params)
    return closed_loop_metrics(kernel, params, setup.initial_errors(params), kernel=compiled)


def _follow_chunk(setup, kernel, limited, compiled, params, backend) -> tuple[dict, list]:
    """Metrics of one chunk of plants: the kernel's metrics-only mode where it applies.

    Also the indices of the cars that reached a steer limit and ran again with it
    (``limited``: :func:`_follow_limited`); each car's record is then that of
    :func:`lazyveh_ctrl.follow_road` on it alone. ``compiled`` is :func:`sweep`'s
    ``kernel=``; the cars run again with the limits take the numpy kernel (the
    compiled one has no actuator).
    """
    from . import follow
    from .follow.run import reaches_limits
    from .simulation import is_saturating

    base = setup.vehicle
    if hasattr(setup, "metrics"):  # feedback='mpc': mpc.MPCRun, the limits hard in its QP
        return setup.metrics(params, FOLLOW_METRICS), []
    if kernel is None:
        plants = ([base.replace(**dict(zip(PARAMETER_UNITS, map(float, row), strict=True)))
                   for row in params] if is_saturating(base) else
                  [Vehicle(*row) for row in params])
        res = follow.run_follow(setup, plants)  # which enforces the limits itself
        metrics = res.metrics
        on = (np.flatnonzero(reaches_limits(res.actuator, metrics.max_delta,
                                            metrics.max_delta_rate)).tolist()
              if res.actuator_limits == "enforced" else [])
        return {k: getattr(metrics, k) for k in FOLLOW_METRICS}, on
    metrics = _follow_metrics(setup, kernel, params, compiled)
    out = {k: getattr(metrics, k) for k in FOLLOW_METRICS}
    if limited is None:
        return out, []
    near = np.flatnonzero(reaches_limits(limited.actuator, metrics.max_delta,
                                         metrics.max_delta_rate))
    if near.size:
        # the cars on a limit, again with it (a batch runs each car as alone, bit for bit)
        again = limited.again()
        redo = _follow_metrics(again, again.kernel, params[near])
        for k in FOLLOW_METRICS:
            out[k] = out[k].copy()
            out[k][near] = getattr(redo, k)
    return out, near.tolist()


# -- the simulate study ---------------------------------------------------------------

#: Cars per block inside a chunk of the simulate study: its memory is that of one
#: block's time series (about 60 MB on a 35 s maneuver), however large the chunk.
_SIMULATE_BLOCK = 256


def _simulate_chunk(params, maneuver, kw):
    """Metrics of a chunk, and ``[(index in the chunk, reason)]`` of the cars that diverged."""
    parts, failed = [], []
    for i in range(0, params.shape[0], _SIMULATE_BLOCK):
        part, bad = _simulate_apart(params[i:i + _SIMULATE_BLOCK], maneuver, kw)
        parts.append(part)
        failed += [(i + j, why) for j, why in bad]
    return {k: np.concatenate([part[k] for part in parts]) for k in parts[0]}, failed


def _simulate_apart(params, maneuver, kw):
    """A block in two batches, the cars that cannot diverge and the others.

    Below their critical speed all along the maneuver cars cannot diverge; the
    others may (:func:`_simulate_bisect`).
    """
    from .plant import below_critical, critical_speeds

    safe = below_critical(float(np.max(maneuver.v_x)), critical_speeds(params))
    if safe.all():
        return _simulate_bisect(params, maneuver, kw)
    out = {k: np.empty(params.shape[0]) for k in SIMULATE_METRICS}
    failed = []
    for group in (np.flatnonzero(safe), np.flatnonzero(~safe)):
        if group.size:
            part, bad = _simulate_bisect(params[group], maneuver, kw)
            for k in out:
                out[k][group] = part[k]
            failed += [(int(group[j]), why) for j, why in bad]
    return out, sorted(failed)


def _simulate_bisect(params, maneuver, kw):
    """One batch; where a car diverges, its halves, down to the cars that diverge (nan)."""
    try:
        return _simulate_block(params, maneuver, kw), []
    except DivergenceError as exc:
        if params.shape[0] == 1:
            label = f"vehicle: {maneuver.name or 'maneuver'}: "
            why = str(exc)[len(label):] if str(exc).startswith(label) else str(exc)
            return {k: np.full(1, math.nan) for k in SIMULATE_METRICS}, [(0, why)]
    half = params.shape[0] // 2
    first, bad_1 = _simulate_bisect(params[:half], maneuver, kw)
    second, bad_2 = _simulate_bisect(params[half:], maneuver, kw)
    return ({k: np.concatenate([first[k], second[k]]) for k in first},
            bad_1 + [(half + j, why) for j, why in bad_2])


def _simulate_block(params, maneuver, kw):
    from .core import derived
    from .plant import below_critical, critical_speeds
    from .simulation import simulate

    cars = [Vehicle(*row) for row in params]
    resp = simulate(cars, maneuver, outputs=["a_y", "r", "beta", "X", "Y", "psi"], **kw)
    t = resp.time
    v_x, delta = maneuver.inputs(t)
    a_y, r, beta, x, y, psi = np.asarray(resp.y)  # (signal, trace, time)
    # the quasi-steady state G(0) delta at the instantaneous speed (eqs. 1.21-1.24), nan at
    # and above the critical speed, where it does not exist
    gains = derived.steady_state(*params.T[:, :, None], v_x[None, :])
    below = below_critical(v_x[None, :], critical_speeds(params)[:, None])
    gains = np.where(below[..., None], gains, np.nan)
    s_r, s_a = gains[..., 1], gains[..., 3]
    return {"max_a_y": np.max(np.abs(a_y), axis=-1),
            "max_yaw_rate": np.max(np.abs(r), axis=-1),
            "max_side_slip": np.max(np.abs(beta), axis=-1),
            # copies: views would keep the block's whole time series alive
            "final_X": x[:, -1].copy(), "final_Y": y[:, -1].copy(),
            "final_psi": psi[:, -1].copy(),
            "max_qss_error_a_y": np.max(np.abs(a_y - s_a * delta), axis=-1),
            "max_qss_error_r": np.max(np.abs(r - s_r * delta), axis=-1)}


# -- driver ---------------------------------------------------------------------------

def _param_rows(vehicle, fields, values) -> np.ndarray:
    """The cars' parameter rows, shape (n, 6): the vehicle's with the varied fields set."""
    params = np.repeat(vehicle.params[None, :], values.shape[0], axis=0)
    for k, f in enumerate(fields):
        params[:, list(PARAMETER_UNITS).index(f)] = values[:, k]
    return params


def _run_chunk(study, vehicle, fields, values, study_kwargs, setup, backend):
    """One chunk: the varied cars' parameter rows -> dict of metric arrays, and failures.

    The failures are ``[(index in the chunk, reason)]`` of the cars whose study failed.
    """
    params = _param_rows(vehicle, fields, values)
    if study == "follow":
        part, limited = _follow_chunk(*setup, params, backend)
        return part, [], limited
    if study == "simulate":
        kw = dict(study_kwargs)
        maneuver = kw.pop("maneuver")
        return (*_simulate_chunk(params, maneuver, kw), [])
    cars = _cars(vehicle, fields, values)
    got = study(cars, **study_kwargs)
    if isinstance(got, Mapping):
        return {k: np.asarray(v) for k, v in got.items()}, [], []
    got = list(got)
    if len(got) != len(cars) or not all(isinstance(g, Mapping) for g in got):
        raise SweepDefinitionError(
            f"a study callable must return one mapping of metrics per car ({len(cars)}), got "
            f"{type(got).__name__} of length {len(got)}")
    return {k: np.array([g[k] for g in got]) for k in got[0]}, [], []


def sweep(study: str | Callable, vehicle: Vehicle, *, grid: Mapping | None = None,
          spread: Mapping | None = None, n: int | None = None, seed: int | None = None,
          executor: Executor | None = None, chunk_size: int = _DEFAULT_CHUNK,
          backend: str = "auto", kernel: str = DEFAULT_KERNEL, **study_kwargs) -> SweepResult:
    r"""Run a study over a parameter grid or a seeded Monte Carlo spread of a car.

    Parameters
    ----------
    study : {'follow', 'simulate'} or callable
        What to run on every varied car (see the module docstring).
    vehicle : Vehicle
        The nominal car: the centre of the spread, the base of the grid, and
        for ``'follow'`` the controller's model.
    grid : dict, optional
        ``{field: values}`` in SI units
        (:data:`lazyveh_ctrl.core.conventions.PARAMETER_UNITS`); the full
        factorial, the last field varying fastest.
    spread : dict, optional
        ``{field: w}``, relative half-widths in [0, 1): each car has the field
        uniform in ``nominal * [1 - w, 1 + w]``, independent across fields.
    n : int
        Number of Monte Carlo cars (with ``spread``), >= 1.
    seed : int, optional
        Seed of :func:`numpy.random.default_rng`; the result depends on it
        only, not on ``executor`` or ``chunk_size``.
    executor : concurrent.futures.Executor, optional
        Runs the chunks (``executor.submit``), e.g. a
        :class:`~concurrent.futures.ProcessPoolExecutor` or a Dask client's
        ``get_executor()``; results are put back in order. Default: serial.
    chunk_size : int
        Cars per chunk (one vectorised batch), >= 1.
    backend : {'auto', 'kernel', 'follow_road'}
        For ``'follow'`` (:data:`BACKENDS`): ``'auto'`` runs the closed loop
        (and every speed profile) on the fast engine through the kernel's
        metrics-only mode
        (:func:`lazyveh_ctrl.core.closedloop.closed_loop_metrics`) and
        everything else through :func:`lazyveh_ctrl.follow.run_follow`;
        ``'kernel'`` runs every run of the fast engine there (linear or
        saturating tire), the open loop at a constant speed too (zero
        feedback gain: today's open-loop trajectories to RK4's truncation
        error, 1e-10 relative on the chapter's roads; memory does not grow
        with the cars; where the cars leave the road its cost is their exact
        projection at every sample, as ``run_follow``'s), and refuses
        another engine; ``'follow_road'`` always takes ``run_follow`` (the
        time series, and the exact projection at every sample). With
        ``feedback='mpc'`` each car is one run of the MPC
        (:class:`lazyveh_ctrl.mpc.MPCRun`; ``'kernel'`` is refused).
    kernel : {'numpy', 'numba'}
        For ``'follow'`` on the kernel's metrics-only mode: the numpy kernel
        (the reference and the default) or its compiled twin (the ``[fast]``
        extra, :mod:`lazyveh_ctrl.core.accel`; the same records to
        round-off, 1e-12), which runs the linear plant at a constant speed
        with the ideal actuator; the cars that reach a steer limit run again
        with it on the numpy kernel.
    **study_kwargs
        ``'follow'``: ``road``, ``v_x`` [m/s] (or a
        :class:`~lazyveh_ctrl.speed_profile.SpeedProfile`) and the option
        keywords of :func:`lazyveh_ctrl.follow_road` (``law``, ``feedback``, ...) and
        ``options`` (a :class:`lazyveh_ctrl.follow.FollowOptions`), each option
        given once (:func:`lazyveh_ctrl.follow.follow_options`).
        ``'simulate'``: ``maneuver`` (a :class:`lazyveh_ctrl.Maneuver`) and
        the keywords of :func:`lazyveh_ctrl.simulate`. A callable: its own.

    Returns
    -------
    SweepResult
        One record per car: the varied fields and the metrics,
        :data:`FOLLOW_METRICS` [m, m, rad, rad, rad/s, m/s^2] or
        :data:`SIMULATE_METRICS` (``max_qss_error_*`` is the largest gap to
        the quasi-steady state :math:`G(0)\delta = -C A^{-1}B\delta + D\delta`
        at the instantaneous speed, eqs. (1.21)-(1.24); nan where the speed
        reaches the car's critical speed). A ``'simulate'`` car whose run
        diverges (:class:`~lazyveh_ctrl.errors.DivergenceError`) has nan
        metrics and its index and reason in ``failures``; the sweep goes on.

    Warns
    -----
    LazyVehWarning
        How many cars diverged, and the first of them with its reason.

    Raises
    ------
    SweepDefinitionError
        Unknown study or field, both or neither of ``grid`` and ``spread``,
        a negative or >= 1 spread, ``n < 1``, a bad ``chunk_size``.
    ResultSizeError
        The records of so many cars would pass the memory limit
        (:data:`RECORD_ENTRY_BYTES`, :func:`lazyveh_ctrl.errors.check_memory`),
        checked before any car is drawn.
    OptionError
        An unknown ``backend``, ``kernel`` or follow option value;
        ``kernel='numba'`` on a sweep its kernel does not run (the message
        says why).
    KernelUnavailableError
        ``kernel='numba'`` without numba (``pip install "lazyveh-ctrl[fast]"``).
    SweepDefinitionError
        ``backend='kernel'`` with ``engine='control'`` or ``'scipy'``.
    InfeasibleRoadError
        ``'follow'`` on a road the nominal car cannot follow (``check=True``).
    TypeError
        Missing or unknown study keywords.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle, roads
    >>> car = Vehicle.from_preset("chapter")
    >>> res = sweep("follow", car, spread={"cornering_stiffness_rear": 0.2}, n=4, seed=1,
    ...             road=roads.chapter_road_2(), v_x=22.0, law="inverse", feedback="lqr")
    >>> len(res), bool(res.summary["max_cross_track_error"]["max"] < 0.1)
    (4, True)
    """
    if not (callable(study) or study in _STUDIES):
        raise SweepDefinitionError(f"study must be 'follow', 'simulate' or a callable, "
                                   f"got {study!r}")
    if not isinstance(vehicle, Vehicle):
        raise TypeError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    check_option("backend", backend, BACKENDS)
    check_kernel(kernel)
    if kernel != DEFAULT_KERNEL and study != "follow":
        raise OptionError(f"kernel={kernel!r} runs sweep('follow', ...)'s kernel; "
                          f"got study {study!r}", argument="kernel")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int | np.integer) \
            or chunk_size < 1:
        raise SweepDefinitionError(f"chunk_size must be an int >= 1, got {chunk_size!r}")
    if (grid is None) == (spread is None):
        raise SweepDefinitionError("give exactly one of grid= (full factorial) and spread= "
                                   "(Monte Carlo)")
    if grid is not None:
        if n is not None or seed is not None:
            raise SweepDefinitionError("n and seed apply to spread=, not to grid=")
        fields, values = _grid_values(grid, study)
    else:
        fields, values = _spread_values(vehicle, spread, n, seed, study)
    bad = np.nonzero(~np.all(values > 0, axis=1))[0]
    if bad.size:
        raise SweepDefinitionError(f"car {int(bad[0])} has a field <= 0")
    setup = None
    if study == "simulate":
        if "maneuver" not in study_kwargs:
            raise TypeError("sweep('simulate', ...) needs the keyword argument maneuver")
        unknown = set(study_kwargs) - _SIMULATE_KWARGS
        if unknown:
            raise TypeError(f"unknown keyword argument(s) for sweep('simulate'): "
                            f"{sorted(unknown)}")
        from .simulation import is_saturating

        if is_saturating(vehicle):
            raise OptionError(f"sweep('simulate', ...) runs the linear model; the vehicle's "
                              f"tire is {vehicle.tire.model}: use sweep('follow', ...) or a "
                              "study callable with lazyveh_ctrl.simulate")
    if study == "follow":
        run = _follow_setup(vehicle, study_kwargs)
        # the chunks get the prepared run and the kernel they share (None: run_follow)
        shared = _follow_kernel(run, backend, _param_rows(vehicle, fields, values))
        if kernel != DEFAULT_KERNEL:
            if shared is None:
                raise OptionError(
                    f"kernel={kernel!r} runs the kernel's metrics-only mode; this sweep takes "
                    "run_follow (for an open loop give backend='kernel', with engine='fast')",
                    argument="kernel")
            from .core.closedloop import check_compiled
            from .simulation import is_saturating

            check_compiled(shared, kernel, plant_rhs=True if is_saturating(vehicle) else None)
        # and the run with the steer limits in its actuator, for the cars that reach one
        setup = (run, shared, _follow_limited(run, shared), kernel)
    chunks = [values[i:i + chunk_size] for i in range(0, values.shape[0], chunk_size)]
    # the follow study's chunks get the prepared run, not the keywords
    kwargs = {} if study == "follow" else study_kwargs
    args = [(study, vehicle, fields, c, kwargs, setup, backend) for c in chunks]
    if executor is None:
        done = [_run_chunk(*a) for a in args]
    else:
        futures = [executor.submit(_run_chunk, *a) for a in args]
        done = [f.result() for f in futures]
    parts = [part for part, _, _ in done]
    failures = {i * chunk_size + j: why for i, (_, bad, _) in enumerate(done) for j, why in bad}
    limited = tuple(i * chunk_size + j for i, (_, _, on) in enumerate(done) for j in on)
    if failures:
        first = min(failures)
        warnings.warn(f"sweep({study!r}): {len(failures)} of {values.shape[0]} cars diverged, "
                      f"their metrics are nan (SweepResult.failures); the first, car {first}: "
                      f"{failures[first]}", LazyVehWarning, stacklevel=2)
    metrics = tuple(parts[0])
    columns = {k: np.concatenate([np.atleast_1d(p[k]) for p in parts]) for k in metrics}
    records = []
    for i, row in enumerate(values):
        rec = {f: float(x) for f, x in zip(fields, row, strict=True)}
        rec.update({k: float(columns[k][i]) for k in metrics})
        records.append(rec)
    return SweepResult(records=records, parameters=tuple(fields), metrics=metrics,
                       seed=None if grid is not None else seed, summary=_summary(columns),
                       failures=failures, limited=limited)
