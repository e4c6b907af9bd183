"""Maneuvers: speed and steer histories, and the chapter's presets.

A :class:`Maneuver` holds the forward speed v_x(t) [m/s] and the steer angle
delta(t) [rad] as piecewise-linear breakpoints, an optional initial state and
its duration. The presets follow the chapter's recipes (Sect. 1.3.1-1.3.2):
they are computed from the vehicle's steady-state responses, not copied from
the printed, rounded numbers.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from .core.conventions import DT
from .core.model import LINEAR_TIRE_A_Y
from .core.reprs import short_repr
from .errors import (
    LinearTireWarning,
    ManeuverError,
    OperatingPointError,
    check_numbers,
    check_positive,
)
from .plant import (
    SPEED_RANGE,
    below_critical,
    check_below_critical,
    check_speed,
    critical_speeds,
    steady_state_gains,
)
from .vehicle import Vehicle

__all__ = [
    "A_X_MAX",
    "CHAPTER_A_Y_MAX",
    "DEFAULT_START_NEEDS",
    "MAX_SAMPLES",
    "MAX_TIME",
    "MIN_STEPS",
    "MIN_STEP_SPACINGS",
    "Maneuver",
    "chapter_merge",
    "check_time_grid",
    "chapter_speed_ramp",
    "chapter_steer_ramp",
    "presets",
    "scenario_pairs",
    "speed_ramp",
    "steer_ramp",
    "time_grid",
]

#: The chapter's printed recipe value of a_y,max = 0.5 g, 4.91 m/s^2 (eqs. 1.71
#: and 1.74). The linear-tire bound itself is
#: :data:`lazyveh_ctrl.core.model.LINEAR_TIRE_A_Y` (0.5 g = 4.905 m/s^2).
CHAPTER_A_Y_MAX = 4.91
#: The chapter's longitudinal-acceleration limit [m/s^2] (Sect. 1.3).
A_X_MAX = 7.5


#: Most samples of a time grid (80 MB per signal): a finer grid is refused.
MAX_SAMPLES = 10**7
#: Fewest steps of a time grid: a maneuver shorter than this many ``dt`` is sampled
#: at its duration / MIN_STEPS (a 5 ms maneuver at dt = 0.01 s would have one step).
MIN_STEPS = 10
#: Largest magnitude of a time in a time grid or a maneuver's breakpoints [s] (11.6 days):
#: doubles there are 1.2e-10 s apart, finer than any step a car needs; near 1e14 s they are
#: 0.016 s apart and no integrator can step.
MAX_TIME = 1e6
#: Smallest step of any time grid, in spacings of doubles at its largest time.
MIN_STEP_SPACINGS = 8
#: Smallest uniform step of a grid relative to the spacing of doubles at its times:
#: below it, t0 + k dt rounds by more than 0.1 % of a step (near 1e14 s doubles
#: are 0.016 s apart), and the integrators cannot step.
_STEP_PER_SPACING = 1e3


def time_grid(maneuvers, dt: float = DT) -> np.ndarray:
    """A common time grid of step ``dt`` holding every breakpoint of every maneuver.

    Parameters
    ----------
    maneuvers : sequence of Maneuver
        One or more maneuvers.
    dt : float
        Step [s], finite and > 0; for maneuvers that last less than
        :data:`MIN_STEPS` steps, their duration / :data:`MIN_STEPS`.

    Returns
    -------
    ndarray
        Multiples of the step from the earliest start to the latest end [s],
        merged with every breakpoint (uniform points within 1e-7 steps, at
        most 1e-9 s, or within :data:`MIN_STEP_SPACINGS` spacings of doubles,
        of a breakpoint give way to it), so that inputs that are linear
        between breakpoints are held exactly by a first-order hold.

    Raises
    ------
    ManeuverError
        If ``maneuvers`` is not a non-empty sequence of :class:`Maneuver`,
        ``dt`` is not finite and > 0, the grid would have more than
        :data:`MAX_SAMPLES` samples (checked before anything is allocated),
        or the times lie so far from 0 that a double cannot hold the step to
        0.1 % (the maneuver must be shifted to start near 0).
    """
    if isinstance(maneuvers, Maneuver):
        maneuvers = [maneuvers]
    try:
        mans = list(maneuvers)
    except TypeError:
        mans = None
    if not mans or not all(isinstance(m, Maneuver) for m in mans):
        raise ManeuverError(f"maneuvers must be one or more Maneuver, got "
                            f"{repr(maneuvers)[:200]}", argument="maneuvers")
    step = check_positive("dt", dt, "s", ManeuverError)
    t0 = min(float(m.time[0]) for m in mans)
    t1 = max(float(m.time[-1]) for m in mans)
    step = min(step, (t1 - t0) / MIN_STEPS)
    n_float = (t1 - t0) / step
    if not n_float < MAX_SAMPLES:
        raise ManeuverError(
            f"a time grid of step dt = {step:g} s over {t1 - t0:g} s would have {n_float:.3g} "
            f"samples, above the limit of {MAX_SAMPLES:g}; use a larger dt (or a shorter "
            "maneuver)", mentions=("dt",))
    resolution = _STEP_PER_SPACING * float(np.spacing(max(abs(t0), abs(t1))))
    if step < resolution:
        raise ManeuverError(
            f"time from {t0!r} to {t1!r} s cannot be sampled at steps of {step:g} s: doubles "
            f"there are {resolution / _STEP_PER_SPACING:.3g} s apart; shift the maneuver's "
            "time to start near 0", argument="time")
    n = int(np.floor(n_float + 1e-9))
    uniform = t0 + step * np.arange(n + 1)  # strictly increasing, from t0
    uniform = uniform[:np.searchsorted(uniform, t1, side="right")]
    breaks = np.unique(np.concatenate([m.time for m in mans]))  # all in [t0, t1]
    # the sorted union of the two (np.union1d's), merged: breakpoints not on the grid go in
    at = np.searchsorted(uniform, breaks)
    on = uniform[np.minimum(at, uniform.size - 1)] == breaks
    grid = np.insert(uniform, at[~on], breaks[~on])
    is_break = np.zeros(grid.size, bool)
    is_break[np.searchsorted(grid, breaks)] = True
    # a uniform point within `near` of a breakpoint gives way to it; breakpoints all stay
    near = max(min(1e-9, 1e-7 * step), _step_floor(t0, t1))
    close = np.diff(grid) <= near
    drop = np.zeros(grid.size, bool)
    drop[1:] = close & is_break[:-1]
    drop[:-1] |= close & is_break[1:]
    drop &= ~is_break
    if drop.any():
        grid = grid[~drop]
    grid[-1] = t1
    return grid


def _as_float_array(values, name: str, unit: str) -> np.ndarray:
    arr = check_numbers(name, values, unit, ManeuverError)
    if arr.ndim != 1 or arr.size < 2:
        raise ManeuverError(f"{name} must be a 1-D sequence of at least 2 values in {unit}, "
                            f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)][0]
        raise ManeuverError(f"{name} must be finite {unit}, got {float(bad)!r}")
    return arr


def check_time_grid(values, name: str = "timepts") -> np.ndarray:
    """Validate a time grid: 1-D, at least 2 finite times, strictly increasing [s].

    Every time is within :data:`MAX_TIME` of 0 and each step at least
    :data:`MIN_STEP_SPACINGS` spacings of doubles at the grid's largest time:
    far from 0 (near 1e14 s doubles are 0.016 s apart) the integrators have no
    step to take.

    Raises
    ------
    ManeuverError
        Naming ``name``, the unit and the offending values.
    """
    t = _as_float_array(values, name, "s")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise ManeuverError(f"{name} must be strictly increasing [s], got {float(t[i])!r} "
                            f"then {float(t[i + 1])!r} at index {i + 1}")
    far = np.abs(t) > MAX_TIME
    if np.any(far):
        raise ManeuverError(
            f"{name} must be within -{MAX_TIME:g} to {MAX_TIME:g} s (doubles there are "
            f"{float(np.spacing(MAX_TIME)):.2g} s apart), got {float(t[far][0])!r} s; shift "
            "the times to start near 0", argument=name)
    floor = _step_floor(t[0], t[-1])
    if np.any(steps < floor):
        i = int(np.argmax(steps < floor))
        raise ManeuverError(
            f"{name} steps must be at least {floor:.3g} s ({MIN_STEP_SPACINGS} spacings of "
            f"doubles near {max(abs(float(t[0])), abs(float(t[-1]))):g} s), got "
            f"{float(steps[i]):.3g} s after index {i}; shift the times to start near 0",
            argument=name)
    return t


def _step_floor(t0: float, t1: float) -> float:
    """The smallest step [s] of a time grid from ``t0`` to ``t1`` (check_time_grid)."""
    return MIN_STEP_SPACINGS * float(np.spacing(max(abs(float(t0)), abs(float(t1)))))


#: The keys of a maneuver file's ``[maneuver]`` table and their units, then the optional ones.
_FILE_KEYS = {"time": "s", "v_x": "m/s", "delta": "rad"}
_FILE_OPTIONAL = ("name", "description", "x0")


def _file_numbers(where: str, key: str, value, unit: str, size: int | None = None) -> list:
    """A TOML array of plain numbers (errors.check_numbers: no booleans, no strings)."""
    try:
        if not isinstance(value, list):
            raise ManeuverError("not an array")
        check_numbers(key, value, unit, ManeuverError)
    except ManeuverError:
        raise ManeuverError(f"{where}: [maneuver] {key}: expected an array of numbers in "
                            f"{unit}, got {repr(value)[:200]}") from None
    if size is not None and len(value) != size:
        raise ManeuverError(f"{where}: [maneuver] {key}: expected {size} numbers ({unit}), "
                            f"got {len(value)}")
    return [float(x) for x in value]


def _breakpoints(name: str, pairs, unit: str) -> np.ndarray:
    """``(t [s], value [unit])`` pairs as an (n, 2) array, n >= 1, times increasing."""
    p = check_numbers(name, pairs, f"(t [s], {name} [{unit}]) pairs", ManeuverError)
    if p.ndim != 2 or p.shape[0] < 1 or p.shape[1] != 2:
        raise ManeuverError(f"{name} must be one or more (t [s], {name} [{unit}]) pairs, got "
                            f"shape {p.shape}", argument=name)
    if np.any(np.diff(p[:, 0]) <= 0) or not np.all(np.isfinite(p)):
        raise ManeuverError(f"{name} breakpoint times must be finite and strictly increasing "
                            f"[s], and values finite, got {p.tolist()}", argument=name)
    return p


#: Why a maneuver without ``x0`` needs its first speed below the critical speed (the
#: guard's words, :func:`lazyveh_ctrl.plant.check_below_critical`).
DEFAULT_START_NEEDS = ("for the default initial state, the steady state at time[0] (give the "
                       "maneuver an x0 to start elsewhere: x0 = [0, 0, 0, 0, 0] is at rest)")


@dataclasses.dataclass(frozen=True, eq=False)
class Maneuver:
    """Piecewise-linear speed and steer histories.

    Parameters
    ----------
    time : array_like
        Breakpoint times [s], strictly increasing, within :data:`MAX_TIME` of 0.
    v_x : array_like
        Forward speed at the breakpoints [m/s], each finite and > 0.
    delta : array_like
        Steer angle at the breakpoints [rad], finite.
    x0 : array_like, optional
        Initial state ``(v_y, r, X, Y, psi)`` [m/s, rad/s, m, m, rad]. By
        default the steady state at ``t = time[0]`` at the origin, heading
        along X, as the chapter does. An oversteer car at or above its
        critical speed has no steady state to start from: give ``x0`` (all
        zeros: at rest, driving straight along X) to run it there.
    name : str
        Label.
    description : str
        One line saying what it is.

    Raises
    ------
    ManeuverError
        Times not strictly increasing or beyond :data:`MAX_TIME`, arrays of
        different length, a speed outside
        :data:`lazyveh_ctrl.plant.SPEED_RANGE`, a non-finite value, or an
        argument of the wrong type. Nothing is simulated then.

    Examples
    --------
    >>> m = Maneuver.from_breakpoints(v_x=[(0, 20.0)], delta=[(0, 0.0), (1, 0.01), (3, 0.01)])
    >>> m.duration
    3.0
    >>> m.inputs([0.5])[1].tolist()
    [0.005]
    """

    time: np.ndarray
    v_x: np.ndarray
    delta: np.ndarray
    x0: np.ndarray | None = None
    name: str = ""
    description: str = ""

    def __post_init__(self):
        t = check_time_grid(self.time, "time")
        v = _as_float_array(self.v_x, "v_x", "m/s")
        d = _as_float_array(self.delta, "delta", "rad")
        if not (t.size == v.size == d.size):
            raise ManeuverError(f"time, v_x and delta must have the same length, got "
                                f"{t.size}, {v.size}, {d.size}")
        try:
            check_speed(v, "v_x")
        except OperatingPointError as exc:  # the one speed range, with the time named
            low, high = SPEED_RANGE
            i = int(np.argmax((v < low) | (v > high)))
            raise ManeuverError(f"{exc} at t = {float(t[i])!r} s", argument="v_x") from None
        for key in ("name", "description"):
            if not isinstance(getattr(self, key), str):
                raise ManeuverError(f"{key} must be a string, got {getattr(self, key)!r}",
                                    argument=key)
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "v_x", v)
        object.__setattr__(self, "delta", d)
        if self.x0 is not None:
            what = "v_y [m/s], r [rad/s], X [m], Y [m], psi [rad]"
            x0 = check_numbers("x0", self.x0, what, ManeuverError)
            if x0.shape != (5,) or not np.all(np.isfinite(x0)):
                raise ManeuverError(f"x0 (the initial state) must be 5 finite values ({what}), "
                                    f"got {x0.tolist()!r}", argument="x0")
            object.__setattr__(self, "x0", x0)

    @classmethod
    def from_breakpoints(cls, *, v_x, delta, x0=None, duration=None, name="",
                         description="") -> Maneuver:
        """Build from separate ``(t, value)`` breakpoint lists for v_x and delta.

        Each history is held constant before its first and after its last
        breakpoint; the two are merged on the union of their times.

        Parameters
        ----------
        v_x : sequence of (float, float)
            ``(t [s], v_x [m/s])`` pairs.
        delta : sequence of (float, float)
            ``(t [s], delta [rad])`` pairs.
        x0 : array_like, optional
            Initial state, see :class:`Maneuver`.
        duration : float, optional
            End time [s]; default the last breakpoint.
        name, description : str
            Labels.
        """
        pv = _breakpoints("v_x", v_x, "m/s")
        pd = _breakpoints("delta", delta, "rad")
        t0 = min(pv[0, 0], pd[0, 0])
        if duration is None:
            t_end = max(pv[-1, 0], pd[-1, 0])
        else:
            t_end = float(check_numbers("duration", duration, "s", ManeuverError))
            if not math.isfinite(t_end):
                raise ManeuverError(f"duration must be a finite end time in s, got {t_end!r}",
                                    argument="duration")
        times = np.union1d(np.concatenate([pv[:, 0], pd[:, 0]]), [t0, t_end])
        times = times[(times >= t0) & (times <= t_end)]
        if times.size < 2:
            raise ManeuverError(f"duration must be > 0 s, got {float(t_end - t0)!r}")
        return cls(times, np.interp(times, pv[:, 0], pv[:, 1]),
                   np.interp(times, pd[:, 0], pd[:, 1]), x0=x0, name=name,
                   description=description)

    @classmethod
    def from_toml(cls, path) -> Maneuver:
        """Read a maneuver file: one ``[maneuver]`` table of breakpoints (SI units).

        ``time = [...]`` [s] (strictly increasing), ``v_x = [...]`` [m/s]
        (> 0) and ``delta = [...]`` [rad], linear between the breakpoints; and
        optionally ``name`` (default: the file's stem), ``description`` and
        ``x0``, the initial state ``[v_y, r, X, Y, psi]`` [m/s, rad/s, m, m,
        rad] (default: the steady state at ``time[0]``). See
        :doc:`/file_formats`.

        Parameters
        ----------
        path : str or path-like
            The file (UTF-8 TOML, at most :data:`~lazyveh_ctrl.errors.MAX_FILE_BYTES`).

        Returns
        -------
        Maneuver
            Validated by the constructor.

        Raises
        ------
        ManeuverError
            A file that cannot be read, is not UTF-8 TOML, holds other tables
            or keys, misses a key, or holds a bad maneuver; the message names
            the file and the key.
        """
        from pathlib import Path

        from .errors import read_toml

        p = Path(path)
        where = f"maneuver file {str(p)!r}"
        doc = read_toml(p, "maneuver file", ManeuverError)
        table = doc.get("maneuver")
        if not isinstance(table, dict) or set(doc) != {"maneuver"}:
            raise ManeuverError(f"{where} must hold one [maneuver] table (and nothing else), "
                                f"got {sorted(doc) or 'an empty file'}")
        unknown = sorted(set(table) - set(_FILE_KEYS) - set(_FILE_OPTIONAL))
        if unknown:
            raise ManeuverError(f"{where}: [maneuver] has unknown keys {unknown}; allowed: "
                                f"{', '.join([*_FILE_KEYS, *_FILE_OPTIONAL])}")
        missing = [k for k in _FILE_KEYS if k not in table]
        if missing:
            raise ManeuverError(f"{where}: [maneuver] is missing {', '.join(missing)} "
                                "(breakpoints of time [s], v_x [m/s] and delta [rad])")
        values = {k: _file_numbers(where, k, table[k], unit) for k, unit in _FILE_KEYS.items()}
        kw = {"name": p.stem, "description": f"breakpoints from {p.name}"}
        for key in ("name", "description"):
            if key in table:
                if not isinstance(table[key], str):
                    raise ManeuverError(f"{where}: [maneuver] {key}: expected a string, got "
                                        f"{repr(table[key])[:200]}")
                kw[key] = table[key]
        if "x0" in table:
            kw["x0"] = _file_numbers(where, "x0", table["x0"],
                                     "v_y [m/s], r [rad/s], X [m], Y [m], psi [rad]", size=5)
        try:
            return cls(values["time"], values["v_x"], values["delta"], **kw)
        except ManeuverError as exc:
            raise ManeuverError(f"{where}: [maneuver] {exc}") from None

    @property
    def duration(self) -> float:
        """Length of the maneuver [s]."""
        return float(self.time[-1] - self.time[0])

    def inputs(self, timepts) -> tuple[np.ndarray, np.ndarray]:
        """``(v_x, delta)`` at the given times, linear between breakpoints."""
        t = np.asarray(timepts, dtype=float)
        return np.interp(t, self.time, self.v_x), np.interp(t, self.time, self.delta)

    def acceleration(self, timepts) -> np.ndarray:
        r"""Longitudinal acceleration :math:`a_x = \dot v_x` [m/s^2] at the given times.

        The slope of the piecewise-linear speed history: on
        ``[time[k], time[k + 1])`` the slope of segment ``k`` (so at a
        breakpoint the later segment's), at the end ``time[-1]`` the last
        segment's, and 0 before the start and after the end, where
        :meth:`inputs` holds ``v_x``. This is the :math:`a_x` that loads
        the axles of a tire with a CG height
        (:func:`lazyveh_ctrl.nonlinear.simulate_nonlinear`, the laziness
        limit).

        Examples
        --------
        >>> m = Maneuver([0.0, 2.0, 4.0], [10.0, 25.0, 25.0], [0.0, 0.0, 0.0])
        >>> m.acceleration([0.0, 1.0, 2.0, 3.0, 4.0, 5.0]).tolist()
        [7.5, 7.5, 0.0, 0.0, 0.0, 0.0]
        """
        t = np.asarray(timepts, dtype=float)
        slope = np.diff(self.v_x) / np.diff(self.time)
        k = np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, slope.size - 1)
        inside = (t >= self.time[0]) & (t <= self.time[-1])
        return np.where(inside, slope[k], 0.0)

    def timepts(self, dt: float = DT) -> np.ndarray:
        """Multiples of ``dt`` [s] from the start, merged with every breakpoint."""
        return time_grid([self], dt)

    def initial_state(self, vehicle: Vehicle) -> np.ndarray:
        """The initial state: ``x0`` if given, else the steady state at ``time[0]``.

        The default is the chapter's choice (eqs. 1.72-1.73 and 1.76-1.77):
        ``v_y = S_y delta``, ``r = S_r delta`` at the first speed and steer,
        at the global origin with heading 0.
        """
        if self.x0 is not None:
            return self.x0.copy()
        check_below_critical(self.v_x[0], critical_speeds(vehicle.params),
                             who=f"vehicle {vehicle.name or '(unnamed)'}",
                             why=DEFAULT_START_NEEDS)
        s = steady_state_gains(vehicle, self.v_x[0])
        return np.array([s[0] * self.delta[0], s[1] * self.delta[0], 0.0, 0.0, 0.0])

    def check(self, vehicle: Vehicle, a_y_max: float = LINEAR_TIRE_A_Y) -> float:
        """Warn if the steady-state lateral acceleration leaves the linear-tire range.

        Parameters
        ----------
        vehicle : Vehicle
            The car.
        a_y_max : float
            Limit [m/s^2]; default 0.5 g, the chapter's bound (Sect. 1.3).

        Returns
        -------
        float
            The largest QSS ``|a_y|`` at the breakpoints [m/s^2] that have a
            steady state (below an oversteer car's critical speed: above it
            there is none to check; 0.0 if no breakpoint has one).

        Warns
        -----
        LinearTireWarning
            If that exceeds ``a_y_max`` by more than 0.5 %.
        """
        steady = below_critical(self.v_x, critical_speeds(vehicle.params))
        s_a = steady_state_gains(vehicle, self.v_x[steady], output="a_y")
        peak = float(np.max(np.abs(s_a * self.delta[steady]), initial=0.0))
        if peak > 1.005 * a_y_max:
            warnings.warn(
                f"maneuver {self.name or '(unnamed)'}: quasi-steady |a_y| reaches "
                f"{peak:.3f} m/s^2, beyond the linear-tire limit {a_y_max:.3f} m/s^2 that the "
                f"chapter assumes", LinearTireWarning, stacklevel=2)
        return peak

    def __repr__(self) -> str:
        return short_repr(self, "name", "time", "v_x", "delta", duration=self.duration)


def speed_ramp(vehicle: Vehicle, v_x_start: float, v_x_end: float, ramp_time: float,
               delta: float, settle: float = 3.0, name: str = "") -> Maneuver:
    """A speed ramp at constant steer, from steady state, then held.

    Parameters
    ----------
    vehicle : Vehicle
        The car (the initial state is its steady state).
    v_x_start, v_x_end : float
        Speeds [m/s].
    ramp_time : float
        Duration of the ramp [s].
    delta : float
        Constant steer angle [rad].
    settle : float
        Time held at the end [s].
    name : str
        Label.
    """
    m = Maneuver([0.0, ramp_time, ramp_time + settle], [v_x_start, v_x_end, v_x_end],
                 [delta] * 3, name=name)
    # the description from the checked numbers (a string argument is refused first)
    m = dataclasses.replace(
        m, description=f"v_x {m.v_x[0]:g} -> {m.v_x[-1]:g} m/s in {m.time[1]:g} s at delta "
                       f"{math.degrees(m.delta[0]):.3g} deg")
    m.check(vehicle)
    return m


def steer_ramp(vehicle: Vehicle, v_x: float, delta_start: float, delta_end: float,
               ramp_time: float, settle: float = 3.0, name: str = "") -> Maneuver:
    """A steer ramp at constant speed, from steady state, then held.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : float
        Constant speed [m/s].
    delta_start, delta_end : float
        Steer angles [rad].
    ramp_time : float
        Duration of the ramp [s].
    settle : float
        Time held at the end [s].
    name : str
        Label.
    """
    m = Maneuver([0.0, ramp_time, ramp_time + settle], [v_x] * 3,
                 [delta_start, delta_end, delta_end], name=name)
    # the description from the checked numbers (a string argument is refused first)
    m = dataclasses.replace(
        m, description=f"delta {math.degrees(m.delta[0]):.3g} -> "
                       f"{math.degrees(m.delta[-1]):.3g} deg in {m.time[1]:g} s at "
                       f"{m.v_x[0]:g} m/s")
    m.check(vehicle)
    return m


def chapter_speed_ramp(vehicle: Vehicle, a_y_max: float = CHAPTER_A_Y_MAX,
                       a_x: float = A_X_MAX) -> Maneuver:
    """Maneuver 1 (Sect. 1.3.1): v_x 10 -> 25 -> 10 m/s at constant steer.

    The speed rises at ``a_x`` from 10 to 25 m/s, is held 2 s, falls back at
    the same rate to 10 m/s and is held to 8 s in the chapter's timing. The
    steer gives ``a_y_max`` in steady state at 25 m/s, eq. (1.71):
    ``delta = a_y_max / S_a(25)``.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    a_y_max : float
        Steady-state lateral acceleration at the top speed [m/s^2].
    a_x : float
        Longitudinal acceleration of the ramps [m/s^2].
    """
    v0, v1 = 10.0, 25.0
    ramp = (v1 - v0) / a_x
    delta = a_y_max / float(steady_state_gains(vehicle, v1, output="a_y"))
    times = [0.0, ramp, ramp + 2.0, 2 * ramp + 2.0, 2 * ramp + 4.0]
    m = Maneuver(times, [v0, v1, v1, v0, v0], [delta] * 5, name="chapter-speed-ramp",
                 description="Maneuver 1: v_x 10 -> 25 -> 10 m/s at a_x = 7.5 m/s^2, "
                             "delta from eq. (1.71)")
    m.check(vehicle)
    return m


def chapter_steer_ramp(vehicle: Vehicle, a_y_max: float = CHAPTER_A_Y_MAX,
                       rate: float = math.radians(1.0), v_x: float = 20.0) -> Maneuver:
    """Maneuver 2 (Sect. 1.3.1): steer 0 -> delta_1 at 1 deg/s at 20 m/s, plus 5 s.

    ``delta_1 = a_y_max / S_a(20)`` (eq. 1.74), ``t_1 = delta_1 / rate``
    (eq. 1.75); the initial state is the steady state at ``delta_0 = 0``
    (eqs. 1.76-1.77).

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    a_y_max : float
        Final steady-state lateral acceleration [m/s^2].
    rate : float
        Steer rate [rad/s].
    v_x : float
        Constant speed [m/s].
    """
    delta_1 = a_y_max / float(steady_state_gains(vehicle, v_x, output="a_y"))
    t_1 = delta_1 / rate
    m = Maneuver([0.0, t_1, t_1 + 5.0], [v_x] * 3, [0.0, delta_1, delta_1],
                 name="chapter-steer-ramp",
                 description="Maneuver 2: delta 0 -> delta_1 (eq. 1.74) at 1 deg/s at 20 m/s")
    m.check(vehicle)
    return m


def chapter_merge(vehicle: Vehicle, settle: float = 2.0) -> Maneuver:
    """The merge of Fig. 1.16: delta 3 -> 0 deg while v_x 10 -> 30 m/s in 3 s."""
    m = Maneuver([0.0, 3.0, 3.0 + settle], [10.0, 30.0, 30.0],
                 [math.radians(3.0), 0.0, 0.0], name="chapter-merge",
                 description="Fig. 1.16: delta 3 -> 0 deg while v_x 10 -> 30 m/s in 3 s")
    m.check(vehicle)
    return m


def scenario_pairs(vehicle: Vehicle, settle: float = 3.0) -> dict[str, tuple[Maneuver, ...]]:
    """The scenario pairs of Figs. 1.16 and 1.19-1.22.

    Returns
    -------
    dict
        ``'fig_1_16_speed'``: 10 -> 25 m/s at delta of eq. (1.71) in 2 s and
        4 s; ``'fig_1_16_steer'``: 0 -> delta_1 (eq. 1.74) at 20 m/s in 1 s
        and 2 s; ``'fig_1_19'``: at 2 deg, 10 -> 25 m/s and 10 -> 30 m/s at
        the same rate 7.5 m/s^2 (2 s and 8/3 s; the chapter prints 2.7 s);
        ``'fig_1_20'``: 10 -> 25 m/s in 2 s and 1 s; ``'fig_1_21'``: at
        20 m/s, 1 -> 2 deg in 1 s and 1 -> 3 deg in 2 s; ``'fig_1_22'``:
        1 -> 2 deg in 1 s and in 0.5 s.
    """
    d2 = math.radians(2.0)
    d_m1 = CHAPTER_A_Y_MAX / float(steady_state_gains(vehicle, 25.0, output="a_y"))
    d_m2 = CHAPTER_A_Y_MAX / float(steady_state_gains(vehicle, 20.0, output="a_y"))
    one, two, three = (math.radians(x) for x in (1.0, 2.0, 3.0))
    sr, st = speed_ramp, steer_ramp
    return {
        "fig_1_16_speed": (sr(vehicle, 10, 25, 2.0, d_m1, settle, "10->25 m/s in 2 s"),
                           sr(vehicle, 10, 25, 4.0, d_m1, settle, "10->25 m/s in 4 s")),
        "fig_1_16_steer": (st(vehicle, 20, 0.0, d_m2, 1.0, settle, "0->delta_1 in 1 s"),
                           st(vehicle, 20, 0.0, d_m2, 2.0, settle, "0->delta_1 in 2 s")),
        "fig_1_19": (sr(vehicle, 10, 25, 15 / A_X_MAX, d2, settle, "10->25 m/s in 2 s"),
                     sr(vehicle, 10, 30, 20 / A_X_MAX, d2, settle, "10->30 m/s in 2.67 s")),
        "fig_1_20": (sr(vehicle, 10, 25, 2.0, d2, settle, "10->25 m/s in 2 s"),
                     sr(vehicle, 10, 25, 1.0, d2, settle, "10->25 m/s in 1 s")),
        "fig_1_21": (st(vehicle, 20, one, two, 1.0, settle, "1->2 deg in 1 s"),
                     st(vehicle, 20, one, three, 2.0, settle, "1->3 deg in 2 s")),
        "fig_1_22": (st(vehicle, 20, one, two, 1.0, settle, "1->2 deg in 1 s"),
                     st(vehicle, 20, one, two, 0.5, settle, "1->2 deg in 0.5 s")),
    }


_PRESETS = {
    "chapter-speed-ramp": chapter_speed_ramp,
    "chapter-steer-ramp": chapter_steer_ramp,
    "chapter-merge": chapter_merge,
}


def presets() -> list[str]:
    """Names of the maneuver presets (for the CLI)."""
    return sorted(_PRESETS)


def from_preset(name: str, vehicle: Vehicle) -> Maneuver:
    """Build a preset maneuver by name for a vehicle.

    Raises
    ------
    ManeuverError
        If the name is unknown.
    """
    if name not in _PRESETS:
        raise ManeuverError(f"unknown maneuver {name!r}; available: {', '.join(presets())}")
    return _PRESETS[name](vehicle)
