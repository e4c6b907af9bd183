"""Identification of a car from a drive log: a vehicle file with honest uncertainty.

Three steps, each a function:

:func:`read_log`
    A CSV drive log (or a mapping of the same columns, such as a pandas
    DataFrame) with ``time [s]``, ``v_x [m/s]``, ``delta [rad]`` (the
    road-wheel steer; or ``steering_wheel_angle [rad]``), ``r [rad/s]`` and
    optionally ``a_y [m/s^2]``, ``v_y [m/s]``, ``beta [rad]``. The headers
    are the ones ``lazyveh-ctrl maneuver --csv`` and ``follow --csv`` write,
    so the toolbox's own output reads back; other columns are ignored.
:func:`fit_steady_state`
    The ISO 4138 data reduction: on the quasi-steady parts of the log (the
    chapter's laziness: where the prior car's transient is within
    ``qss_fraction`` of its quasi-steady state), a linear regression of the
    steer on the path curvature and the lateral acceleration gives the
    understeer gradient, hence the stability factor K (eq. 1.31), and the
    steer offset; with a steering-wheel log also the steering ratio, which
    only a spread of speeds separates from K.
:func:`fit_transient`
    An output-error fit of the linear plant (1.14) to the log's yaw rate
    (and lateral acceleration, side slip where logged) with
    :func:`scipy.optimize.least_squares` on the fast engine
    (:func:`lazyveh_ctrl.simulate`): C1, C2 and optionally I_z, a steer
    offset, the steering ratio and the steering system's delay T_d and lag
    tau_s, with the Jacobian from finite differences (one batch run; central
    at the solution) and the parameter covariance from it.
    :func:`variational_sensitivities` solves the variational equations on
    an independent integrator, to check those differences.

Both fits return an :class:`Identification`: estimates, standard errors, 95 %
intervals, the correlation matrix, a plain-words identifiability verdict, and
the identified :class:`~lazyveh_ctrl.Vehicle`; :func:`vehicle_toml` writes it
as a vehicle file with the estimates in a comment block.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .errors import LazyVehError, check_option, plain, read_bytes
from .vehicle import PARAMETER_RANGES, Vehicle

__all__ = [
    "AUTOCORRELATION_SIGMAS",
    "CORRELATION_LIMIT",
    "DriveLog",
    "DriveLogError",
    "FIT_PARAMETERS",
    "Identification",
    "IdentificationError",
    "LOG_UNITS",
    "PLAN_NOISE",
    "RATIO_CORRELATION_GOAL",
    "fit_steady_state",
    "fit_transient",
    "lagged",
    "model_outputs",
    "plan_experiment",
    "planned_drive",
    "ratio_correlation_bound",
    "read_log",
    "variational_sensitivities",
    "vehicle_toml",
]

#: The columns of a drive log and their SI units, as ``maneuver --csv`` writes them.
LOG_UNITS = {"time": "s", "v_x": "m/s", "delta": "rad", "steering_wheel_angle": "rad",
             "r": "rad/s", "a_y": "m/s^2", "v_y": "m/s", "beta": "rad"}
#: Columns a log may leave out (``delta`` or ``steering_wheel_angle``: one of them).
OPTIONAL_COLUMNS = ("a_y", "v_y", "beta")
#: Fewest samples of a log.
MIN_SAMPLES = 20
#: Lowest forward speed of a log [m/s]: below it the bicycle model's slip angles
#: (v_y / v_x) are not small and the curvature r / v_x is noise.
MIN_SPEED = 1.0
#: Largest plausible road-wheel steer [rad] (57 deg): a log above it is in degrees.
MAX_ROAD_STEER = 1.0
#: Largest plausible steering-wheel angle [rad] (two turns): a log above it is in degrees.
MAX_WHEEL_ANGLE = 4 * math.pi
#: Least peak lateral acceleration v_x r of a log with something to fit [m/s^2].
MIN_TURN_A_Y = 0.1
#: Absolute correlation of two estimates above which the log does not separate them.
CORRELATION_LIMIT = 0.99
#: Relative standard error above which an estimate counts as not determined.
RELATIVE_ERROR_LIMIT = 0.25
#: The correlation of K and the steering ratio below which the verdict's advice aims
#: (:func:`ratio_correlation_bound`).
RATIO_CORRELATION_GOAL = 0.5
#: Relative standard error within which two estimates correlated above
#: :data:`CORRELATION_LIMIT` still count as separated (each pinned down).
SEPARATED_ERROR = 0.02

#: The parameters :func:`fit_transient` can fit: the Vehicle field (None: not a
#: field) and the unit of each.
FIT_PARAMETERS = {
    "C1": ("cornering_stiffness_front", "N/rad"),
    "C2": ("cornering_stiffness_rear", "N/rad"),
    "I_z": ("yaw_inertia", "kg m^2"),
    "delta_0": (None, "rad"),
    "steering_ratio": (None, "1"),
    "T_d": (None, "s"),
    "tau_s": (None, "s"),
}
#: Largest actuator delay a fit tries [s].
MAX_DELAY = 1.0
#: Largest actuator lag (time constant) a fit tries [s].
MAX_LAG = 1.0
#: Plausible steering ratios (steering-wheel angle per road-wheel steer).
STEERING_RATIO_RANGE = (1.0, 100.0)


class DriveLogError(LazyVehError):
    """A drive log that cannot be used: a missing, non-monotonic or non-finite column ..."""


class IdentificationError(LazyVehError):
    """A log with nothing to fit, or a fit that did not converge (no vehicle is returned)."""


# -- the log ------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class DriveLog:
    """A checked drive log: SI arrays on one strictly increasing time grid.

    Attributes
    ----------
    time : ndarray
        Sample times [s].
    v_x : ndarray
        Forward speed [m/s], >= :data:`MIN_SPEED`.
    r : ndarray
        Yaw rate [rad/s].
    delta : ndarray or None
        Road-wheel steer [rad].
    steering_wheel_angle : ndarray or None
        Steering-wheel angle [rad] (when ``delta`` is not logged).
    a_y, v_y, beta : ndarray or None
        Lateral acceleration [m/s^2], lateral velocity [m/s], side slip [rad],
        where logged.
    source : str
        Where it was read from.
    dropped : int
        Rows with a non-finite value that were dropped (``nan="drop"``).
    """

    time: np.ndarray
    v_x: np.ndarray
    r: np.ndarray
    delta: np.ndarray | None = None
    steering_wheel_angle: np.ndarray | None = None
    a_y: np.ndarray | None = None
    v_y: np.ndarray | None = None
    beta: np.ndarray | None = None
    source: str = ""
    dropped: int = 0

    @property
    def measured(self) -> dict[str, np.ndarray]:
        """The logged outputs a fit compares: ``r``; ``a_y``, ``v_y`` (or ``beta``) if logged."""
        out = {"r": self.r}
        if self.a_y is not None:
            out["a_y"] = self.a_y
        if self.v_y is not None:
            out["v_y"] = self.v_y
        elif self.beta is not None:
            out["beta"] = self.beta
        return out

    def road_steer(self, steering_ratio: float | None = None, delta_0: float = 0.0,
                   T_d: float = 0.0, tau_s: float = 0.0):
        """The road-wheel steer [rad]: ``delta - delta_0``, or the wheel angle / ratio - delta_0.

        With an actuator delay ``T_d`` [s] the wheels follow the logged steer
        ``T_d`` late (linear between samples, the first sample held before it);
        with a lag ``tau_s`` [s] > 0, through the first-order lag of "The
        steering system" (:func:`lagged`, exact at the samples).

        Raises
        ------
        IdentificationError
            A steering-wheel log without ``steering_ratio``.
        """
        if tau_s > 0:
            return lagged(self.time, self.road_steer(steering_ratio, delta_0, T_d), tau_s)
        if T_d:
            late = self.time - T_d
            return np.interp(late, self.time, self.road_steer(steering_ratio, delta_0))
        if self.delta is not None:
            return self.delta - delta_0
        if steering_ratio is None:
            raise IdentificationError(
                "steering_ratio is needed for a log of steering_wheel_angle [rad] (no delta "
                "column): give it, or estimate it with fit_steady_state or by fitting "
                "'steering_ratio'", argument="steering_ratio")
        return self.steering_wheel_angle / steering_ratio - delta_0


def lagged(timepts, u, tau_s: float) -> np.ndarray:
    r"""A first-order lag of a signal linear between samples, exact at the samples.

    The steering system's lag :math:`\tau_s \dot\delta = u - \delta`
    (:mod:`lazyveh_ctrl.actuator`), from rest (:math:`\delta = u` at the
    first sample). On a piece of slope :math:`s_k` and length :math:`h_k`,
    :math:`z = \delta - u` obeys :math:`z_{k+1} = e_k z_k + (e_k - 1)
    \tau_s s_k` with :math:`e_k = e^{-h_k / \tau_s}`: one recursion, a
    linear filter on a uniform grid (:func:`scipy.signal.lfilter`).

    Parameters
    ----------
    timepts : ndarray, shape (n,)
        Strictly increasing times [s].
    u : ndarray, shape (n,)
        The lag's input at ``timepts``, linear between them.
    tau_s : float
        The time constant [s]; <= 0 returns ``u`` (no lag).

    Returns
    -------
    ndarray, shape (n,)
        The lag's output at ``timepts``.
    """
    u = np.asarray(u, dtype=float)
    if not tau_s > 0:
        return u
    h = np.diff(timepts)
    e = np.exp(-h / tau_s)
    c = (e - 1.0) * tau_s * (np.diff(u) / h)
    z = np.empty_like(u)
    z[0] = 0.0
    if np.ptp(h) <= 1e-9 * h[0]:
        from scipy.signal import lfilter

        z[1:] = lfilter([1.0], [1.0, -float(np.mean(e))], c)
    else:
        zk = 0.0
        for k, (ek, ck) in enumerate(zip(e.tolist(), c.tolist(), strict=True)):
            zk = ek * zk + ck
            z[k + 1] = zk
    return u + z


def _header_name(text: str) -> tuple[str, str | None]:
    """``name [unit]`` -> (name, unit); a bare name -> (name, None)."""
    text = text.strip()
    if text.endswith("]") and "[" in text:
        name, _, unit = text[:-1].partition("[")
        return name.strip(), unit.strip()
    return text, None


def _columns_from_csv(path) -> tuple[dict[str, tuple[str | None, object]], str]:
    import io

    where = f"drive log {str(path)!r}"
    raw = read_bytes(path, "drive log", DriveLogError, "CSV")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DriveLogError(f"{where} is not UTF-8 text (byte {exc.start}); a drive log is "
                            "UTF-8 (or ASCII) CSV") from None
    head, _, body = text.partition("\n")
    if not head.strip():
        raise DriveLogError(f"{where} has no header line ('time [s],v_x [m/s],...')")
    names = [_header_name(h) for h in head.rstrip("\r").split(",")]
    wanted = {n: i for i, (n, _) in enumerate(names) if n in LOG_UNITS}
    if not body.strip():
        raise DriveLogError(f"{where} has a header and no rows")
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2,
                          usecols=sorted(wanted.values()) or None, dtype=float)
    except ValueError as exc:
        raise DriveLogError(f"{where}: a value that is not a number ({exc}); every value of "
                            f"the columns {', '.join(wanted)} must be a number") from None
    at = {i: k for k, i in enumerate(sorted(wanted.values()))}
    return {n: (names[i][1], data[:, at[i]]) for n, i in wanted.items()}, where


def _columns_from_mapping(data) -> tuple[dict, str]:
    cols = {}
    for key in list(data.keys()):
        name, unit = _header_name(str(key))
        if name in LOG_UNITS:
            cols[name] = (unit if unit is not None else LOG_UNITS[name], data[key])
    return cols, "drive log (mapping)"


def read_log(source, *, nan: str = "refuse") -> DriveLog:
    """Read and check a drive log.

    Parameters
    ----------
    source : path-like or mapping
        A CSV file whose header names each column with its unit
        (``time [s],v_x [m/s],delta [rad],r [rad/s],...``, as ``lazyveh-ctrl
        maneuver --csv`` writes), or a mapping (a dict, a pandas DataFrame)
        of the same columns, keyed ``"r [rad/s]"`` or ``"r"`` (SI units).
        Columns not in :data:`LOG_UNITS` are ignored. The file goes through
        the size rule of every file read (a regular file of at most
        :data:`~lazyveh_ctrl.errors.MAX_FILE_BYTES`: :func:`lazyveh_ctrl.errors.read_bytes`),
        and must be UTF-8.
    nan : {'refuse', 'drop'}
        What a row with a non-finite value in a used column does: refused
        (default), or dropped, the count kept in :attr:`DriveLog.dropped`.

    Returns
    -------
    DriveLog

    Raises
    ------
    DriveLogError
        One line naming the column: a missing column (``time``, ``v_x``,
        ``r``, and ``delta`` or ``steering_wheel_angle``), a unit other than
        the SI one of :data:`LOG_UNITS`, a value that is not a number, a
        non-finite value (with ``nan='refuse'``), times not strictly
        increasing, fewer than :data:`MIN_SAMPLES` samples, a speed below
        :data:`MIN_SPEED`, or a steer too large to be in radians (a log in
        degrees: :data:`MAX_ROAD_STEER`, :data:`MAX_WHEEL_ANGLE`).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0.0, 1.0, 0.01)
    >>> log = read_log({"time [s]": t, "v_x [m/s]": 20 + 0 * t, "delta [rad]": 0.01 + 0 * t,
    ...                 "r [rad/s]": 0.07 + 0 * t})
    >>> log.time.size, sorted(log.measured)
    (100, ['r'])
    >>> read_log({"time": t, "v_x": 20 + 0 * t, "delta": 0 * t})
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.identify.DriveLogError: drive log (mapping): no column 'r [rad/s]' (the yaw rate)
    """
    check_option("nan", nan, ("refuse", "drop"))
    if isinstance(source, dict) or hasattr(source, "keys"):
        cols, where = _columns_from_mapping(source)
    else:
        cols, where = _columns_from_csv(source)
    what = {"time": "the sample times", "v_x": "the forward speed", "r": "the yaw rate"}
    for name in ("time", "v_x", "r"):
        if name not in cols:
            raise DriveLogError(f"{where}: no column '{name} [{LOG_UNITS[name]}]' ({what[name]})")
    if "delta" not in cols and "steering_wheel_angle" not in cols:
        raise DriveLogError(f"{where}: no column 'delta [rad]' (the road-wheel steer) nor "
                            "'steering_wheel_angle [rad]'")
    if "delta" in cols:
        cols.pop("steering_wheel_angle", None)
    arrays = {}
    for name, (unit, values) in cols.items():
        if unit != LOG_UNITS[name]:
            raise DriveLogError(f"{where}: column {name} is in [{unit}]; it must be in "
                                f"[{LOG_UNITS[name]}] (SI units, as the toolbox writes them)")
        try:
            arr = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise DriveLogError(f"{where}: column {name} [{unit}] must be numbers") from None
        if arr.ndim != 1:
            raise DriveLogError(f"{where}: column {name} [{unit}] must be one value per row, "
                                f"got shape {arr.shape}")
        arrays[name] = arr
    sizes = {a.size for a in arrays.values()}
    if len(sizes) != 1:
        raise DriveLogError(f"{where}: the columns have different lengths "
                            f"{ {n: a.size for n, a in arrays.items()} }")
    bad = np.zeros(arrays["time"].size, dtype=bool)
    for name, arr in arrays.items():
        row = ~np.isfinite(arr)
        if nan == "refuse" and row.any():
            i = int(np.argmax(row))
            raise DriveLogError(
                f"{where}: column {name} [{LOG_UNITS[name]}] has {int(row.sum())} non-finite "
                f"value(s), the first {plain(arr[i])} in row {i + 1}; clean the log or read it "
                "with nan='drop' (--drop-nan) to drop those rows")
        bad |= row
    if bad.any():
        arrays = {n: a[~bad] for n, a in arrays.items()}
    t = arrays["time"]
    if t.size < MIN_SAMPLES:
        raise DriveLogError(f"{where}: {t.size} samples, fewer than the {MIN_SAMPLES} a fit "
                            "needs" + (f" ({int(bad.sum())} non-finite rows dropped)"
                                       if bad.any() else ""))
    step = np.diff(t)
    if np.any(step <= 0):
        i = int(np.argmax(step <= 0))
        raise DriveLogError(f"{where}: column time [s] must be strictly increasing, got "
                            f"{plain(t[i])} then {plain(t[i + 1])} (row {i + 2})")
    v = arrays["v_x"]
    if np.any(v < MIN_SPEED):
        i = int(np.argmax(v < MIN_SPEED))
        raise DriveLogError(
            f"{where}: column v_x [m/s] must be >= {MIN_SPEED:g} m/s (the bicycle model needs "
            f"the car moving), got {plain(v[i])} at time {plain(t[i])} s; cut the log to where "
            "the car drives")
    for name, limit in (("delta", MAX_ROAD_STEER), ("steering_wheel_angle", MAX_WHEEL_ANGLE)):
        if name in arrays:
            peak = float(np.max(np.abs(arrays[name])))
            if peak > limit:
                raise DriveLogError(
                    f"{where}: column {name} [rad] reaches {peak:.4g} rad "
                    f"({math.degrees(peak):.4g} deg), beyond any car (at most {limit:.4g} "
                    f"rad); it looks like degrees: {peak:.4g} deg is "
                    f"{math.radians(peak):.4g} rad")
    return DriveLog(**arrays, source=where, dropped=int(bad.sum()))


def _check_turning(log: DriveLog) -> None:
    """Refuse a log of straight driving: nothing to fit (not the prior returned)."""
    peak = float(np.max(np.abs(log.v_x * log.r)))
    if peak < MIN_TURN_A_Y:
        raise IdentificationError(
            f"{log.source}: nothing to fit: the log is straight driving (peak v_x r = "
            f"{peak:.3g} m/s^2, below {MIN_TURN_A_Y:g} m/s^2); drive turns (a steer ramp, "
            "a sine) at several speeds")


def _speed_weight(K: float, v):
    """:math:`u = v^2 / (1 + K v^2)`: a steady point's K-sensitivity per ratio-sensitivity."""
    return v * v / (1.0 + K * v * v)


def ratio_correlation_bound(vehicle: Vehicle, v_low: float, v_high: float,
                            goal: float = RATIO_CORRELATION_GOAL) -> dict:
    r"""The least correlation of K and the steering ratio steady turns at two speeds can give.

    In a steady turn (eq. 1.31) the steering-wheel angle is :math:`\theta =
    i_s (\delta_0 + l\kappa + l K a_y)`, with :math:`\delta = l \kappa (1 + K
    v_x^2)` the road-wheel steer. A steady point's sensitivities are
    :math:`\partial\theta/\partial i_s = \delta` and
    :math:`\partial\theta/\partial K = i_s l a_y = i_s \delta u` with

    .. math:: u = \frac{l a_y}{\delta} = \frac{v_x^2}{1 + K v_x^2},

    so the Fisher information of a log of steady points (left and right
    turns alike, so that the offset :math:`\delta_0` is apart) gives
    :math:`\mathrm{corr}(K, i_s) = -E_w[u] / \sqrt{E_w[u^2]}`, the
    weights :math:`w \propto n \delta^2` (points times squared steer at each
    speed). Its magnitude is least for two speeds at the ends of the range,
    with the share :math:`u_{lo} / (u_{lo} + u_{hi})` of the weight at the
    high one:

    .. math:: |\mathrm{corr}(K, i_s)| \ge \frac{2 s}{1 + s^2},\qquad
              s = \sqrt{u(v_{high}) / u(v_{low})},

    reached with as many steady points at each speed and :math:`s` times the
    road-wheel steer at the low one (the same yaw rate, for a neutral car).
    The ratio is measured by the kinematic part :math:`l\kappa` of the steer,
    which only slow turns show apart from the understeer part: speeds 10 to
    30 m/s cannot bring the correlation below 0.6 (a neutral car; an
    understeering car's :math:`u` spreads less), and 0.5 needs
    :math:`s > 2 + \sqrt 3`. Noise on the yaw rate instead of the wheel
    angle changes the weights, not the bound.

    Parameters
    ----------
    vehicle : Vehicle
        The car (its K, eq. 1.31).
    v_low, v_high : float
        The lowest and highest speed of the drive [m/s], ``v_low <= v_high``,
        below the critical speed.
    goal : float
        A correlation to reach, in (0, 1) (default :data:`RATIO_CORRELATION_GOAL`).

    Returns
    -------
    dict
        ``correlation`` (the bound), ``steer_ratio`` (the road-wheel steer at
        ``v_low`` per steer at ``v_high`` that reaches it, as many points at
        each), ``high_share`` (the weight at ``v_high``), and ``v_low_goal``
        [m/s]: the highest low speed with which ``v_high`` reaches ``goal``.

    Examples
    --------
    >>> car = Vehicle.from_preset("chapter")
    >>> round(ratio_correlation_bound(car, 10.0, 30.0)["correlation"], 3)
    0.764
    >>> b = ratio_correlation_bound(car, 3.0, 30.0)
    >>> round(b["correlation"], 3), round(b["v_low_goal"], 2)
    (0.289, 5.53)
    """
    from .errors import check_positive
    from .plant import check_below_critical, critical_speeds

    v_low = check_positive("v_low", v_low, "m/s", IdentificationError)
    v_high = check_positive("v_high", v_high, "m/s", IdentificationError)
    goal = check_positive("goal", goal, "1", IdentificationError)
    if not goal < 1:
        raise IdentificationError(f"goal must be in (0, 1), got {goal!r}", argument="goal")
    if v_low > v_high:
        raise IdentificationError(f"v_low must be <= v_high = {v_high:g} m/s, got {v_low!r} "
                                  "m/s", argument="v_low")
    check_below_critical(v_high, float(critical_speeds(vehicle.params)), name="v_high")
    K = vehicle.stability_factor
    u_lo, u_hi = _speed_weight(K, v_low), _speed_weight(K, v_high)
    s = math.sqrt(u_hi / u_lo)
    need = (1.0 + math.sqrt(1.0 - goal * goal)) / goal  # 2 s / (1 + s^2) = goal
    u_goal = u_hi / need**2
    return {"correlation": 2.0 * s / (1.0 + s * s), "steer_ratio": s,
            "high_share": u_lo / (u_lo + u_hi),
            "v_low_goal": math.sqrt(u_goal / (1.0 - K * u_goal))}


# -- results ----------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Identification:
    """Estimates of a fit, their uncertainty, and the identified car.

    Attributes
    ----------
    method : str
        ``'steady'`` (:func:`fit_steady_state`) or ``'transient'`` (:func:`fit_transient`).
    names : tuple of str
        The estimated parameters.
    values, stderr : ndarray
        Estimates and their standard errors, in :attr:`units`.
    low, high : ndarray
        The ``level`` confidence interval of each (Student t with :attr:`dof`).
    units : tuple of str
    correlation : ndarray, shape (p, p)
        Correlation matrix of the estimates (nan where not determined).
    level : float
        Confidence level of the intervals.
    dof : int
        Residual degrees of freedom (samples used - parameters).
    vehicle : Vehicle or None
        The identified car (the prior's other fields); None where the fit
        gives no plausible car (``notes['no_vehicle']`` says why).
    prior : Vehicle
        The car the fit started from.
    determined : tuple of bool
        Whether the log determines each estimate (:attr:`verdict` says why not).
    verdict : str
        The identifiability verdict, in plain words.
    residual_rms : dict
        RMS of (log - fitted model) per compared signal, in its unit.
    notes : dict
        What else the fit reports (samples used, cost, evaluations, derived values).
    """

    method: str
    names: tuple
    values: np.ndarray
    stderr: np.ndarray
    low: np.ndarray
    high: np.ndarray
    units: tuple
    correlation: np.ndarray
    level: float
    dof: int
    vehicle: Vehicle
    prior: Vehicle
    determined: tuple
    verdict: str
    residual_rms: dict
    notes: dict

    def __getitem__(self, name: str) -> float:
        return float(self.values[self.names.index(name)])

    @property
    def multiple_correlation(self) -> np.ndarray:
        """Each estimate's correlation with the best linear combination of the others."""
        return _multiple_correlation(self.correlation)

    @property
    def ratio_correlation(self) -> float:
        """The steering ratio's correlation with the other estimates (nan: no ratio fitted).

        Its :attr:`multiple_correlation`: with the best linear combination of
        the stiffness (K, or C1 and C2) and the offset; above 0.99 for a log
        at one speed, and for a steady fit never below
        :func:`ratio_correlation_bound` of the log's speeds.
        """
        if "steering_ratio" not in self.names:
            return math.nan
        return float(self.multiple_correlation[self.names.index("steering_ratio")])

    def interval(self, name: str) -> tuple[float, float]:
        """The confidence interval of ``name`` (in its unit)."""
        i = self.names.index(name)
        return float(self.low[i]), float(self.high[i])

    def to_dict(self) -> dict:
        """A JSON-ready dict (SI units, None where not finite)."""
        from .core.conventions import finite_or_none

        return {
            "method": self.method, "level": self.level, "dof": self.dof,
            "estimates": {n: {"value": finite_or_none(float(v)),
                              "stderr": finite_or_none(float(s)),
                              "low": finite_or_none(float(lo)),
                              "high": finite_or_none(float(hi)),
                              "unit": u, "determined": bool(d)}
                          for n, v, s, lo, hi, u, d in zip(
                              self.names, self.values, self.stderr, self.low, self.high,
                              self.units, self.determined, strict=True)},
            "correlation": finite_or_none(self.correlation),
            "verdict": self.verdict, "residual_rms": self.residual_rms,
            "vehicle": None if self.vehicle is None else {
                k: v for k, v in self.vehicle.to_dict().items() if k not in ("tire", "actuator")},
            "notes": self.notes,
        }

    def plot(self, log: DriveLog, ax=None):
        """The log against the fitted and the prior model, and the residuals.

        See :func:`lazyveh_ctrl.plotting.identify.plot_fit`.
        """
        from .plotting.identify import plot_fit

        if self.vehicle is None:
            raise IdentificationError(f"{self.notes['log']}: no fitted model to draw: "
                                      f"{self.notes['no_vehicle']}")
        return plot_fit(self, log, ax=ax)

    def model_inputs(self) -> dict:
        """The steer offset and steering ratio of the fitted model (for :func:`model_outputs`)."""
        out = {"delta_0": 0.0, "steering_ratio": self.notes.get("steering_ratio"), "T_d": 0.0,
               "tau_s": 0.0}
        for name in ("delta_0", "steering_ratio", "T_d", "tau_s"):
            if name in self.names and self.method == "transient":
                out[name] = self[name]
        return out

    def __repr__(self) -> str:
        rows = ", ".join(f"{n}={v:.6g}+-{s:.2g}" for n, v, s in
                         zip(self.names, self.values, self.stderr, strict=True))
        return f"<Identification {self.method}: {rows}>"


#: Lag-1 autocorrelation of a signal's residuals, in units of its white-noise spread
#: 1/sqrt(N), above which :func:`fit_transient` takes the Newey-West covariance.
AUTOCORRELATION_SIGMAS = 4.0


def _autocorrelation(resid: np.ndarray, signals: int) -> np.ndarray:
    """Lag-1 autocorrelation of each signal's residuals (``resid`` signal-major)."""
    e = resid.reshape(signals, -1)
    e = e - e.mean(axis=1, keepdims=True)
    den = np.maximum(np.sum(e * e, axis=1), 1e-300)
    return np.sum(e[:, 1:] * e[:, :-1], axis=1) / den


def _newey_west(jac: np.ndarray, resid: np.ndarray, signals: int) -> np.ndarray:
    r"""The score matrix :math:`\Omega` of autocorrelated residuals (Newey-West, Bartlett).

    The scores of each sample, :math:`g_t = \sum_s J_{st} e_{st}` over the
    signals (which share the input's errors), and :math:`\Omega = \sum_{|k|
    \le L} (1 - |k| / (L + 1)) \sum_t g_t g_{t+k}^T` with the bandwidth
    :math:`L = \lceil 4 (N / 100)^{2/9} \rceil` of Newey and West (1994).
    """
    p = jac.shape[1]
    g = (jac * resid[:, None]).reshape(signals, -1, p).sum(axis=0)
    n = g.shape[0]
    lags = min(n - 1, math.ceil(4.0 * (n / 100.0) ** (2.0 / 9.0)))
    omega = g.T @ g
    for k in range(1, lags + 1):
        cross = g[k:].T @ g[:-k]
        omega += (1.0 - k / (lags + 1.0)) * (cross + cross.T)
    return omega


def _uncertainty(jac: np.ndarray, resid: np.ndarray, level: float, signals: int = 0):
    r"""Standard errors, correlation and the t factor from a (weighted) Jacobian.

    ``cov = s^2 (J^T J)^-1`` with ``s^2 = |e|^2 / (N - p)`` (the residual
    variance); directions the data does not see (a singular value below
    1e-10 of the largest) get an infinite standard error. With ``signals``
    (an output-error fit's residuals, signal-major) whose lag-1
    autocorrelation exceeds :data:`AUTOCORRELATION_SIGMAS` / sqrt(N) for a
    signal (errors the white-noise model does not hold: a quantised steer,
    a model error), the sandwich :math:`(J^T J)^{-1} \Omega (J^T J)^{-1}`
    with :func:`_newey_west`'s :math:`\Omega` instead, scaled by
    :math:`N / (N - p)`. Returns the covariance's name last.
    """
    from scipy import stats

    n, p = jac.shape
    dof = max(n - p, 1)
    s2 = float(resid @ resid) / dof
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    blind = sv <= 1e-10 * sv[0]
    with np.errstate(divide="ignore"):
        inv = np.where(blind, np.inf, 1.0 / np.where(blind, 1.0, sv) ** 2)
    kind = "white"
    if signals and not blind.any():
        rho = _autocorrelation(resid, signals)
        if np.max(rho) > AUTOCORRELATION_SIGMAS / math.sqrt(n / signals):
            kind = f"newey-west (residual lag-1 autocorrelation up to {np.max(rho):.3g})"
    if kind != "white":
        bread = (vt.T * inv) @ vt
        cov = bread @ _newey_west(jac, resid, signals) @ bread * (n / dof)
    elif blind.any():
        cov = np.full((p, p), np.nan)
        seen = ~np.any(np.abs(vt[blind]) > 1e-8, axis=0)
        good = vt[~blind]
        sub = (good.T * inv[~blind]) @ good * s2
        np.fill_diagonal(cov, np.inf)
        cov[np.ix_(seen, seen)] = sub[np.ix_(seen, seen)]
    else:
        cov = (vt.T * inv) @ vt * s2
    stderr = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(stderr, stderr)
    corr[~np.isfinite(corr)] = np.nan
    np.fill_diagonal(corr, 1.0)
    return stderr, corr, float(stats.t.ppf(0.5 + level / 2, dof)), dof, cov, kind


def _multiple_correlation(corr: np.ndarray) -> np.ndarray:
    """Each estimate's correlation with the best linear combination of the others.

    :math:`R_i^2 = 1 - 1 / (C^{-1})_{ii}` of the correlation matrix :math:`C`
    (nan where a row is not finite): a pair of estimates may each correlate
    little with a third while their combination (K of C1 and C2) trades
    against it.
    """
    p = corr.shape[0]
    out = np.full(p, np.nan)
    good = np.all(np.isfinite(corr), axis=1)
    if p < 2 or good.sum() < 2:
        return out
    sub = corr[np.ix_(good, good)]
    try:
        inv_diag = np.diag(np.linalg.inv(sub))
    except np.linalg.LinAlgError:
        inv_diag = np.full(sub.shape[0], np.inf)
    with np.errstate(divide="ignore"):
        out[good] = np.sqrt(np.clip(1.0 - 1.0 / inv_diag, 0.0, 1.0))
    return out


def _ratio_advice(log: DriveLog, vehicle: Vehicle | None, one_speed: bool) -> str:
    """What drive separates the steering ratio from K (:func:`ratio_correlation_bound`)."""
    v_lo, v_hi = float(np.min(log.v_x)), float(np.max(log.v_x))
    top = max(v_hi, 30.0)
    try:
        goal = ratio_correlation_bound(vehicle, min(v_lo, top), top)
        here = ratio_correlation_bound(vehicle, v_lo, v_hi)["correlation"]
    except (LazyVehError, TypeError, AttributeError):
        return "drive steady turns at walking pace (5 m/s) as well as fast ones"
    slow = (f"drive steady turns, left and right, at {goal['v_low_goal']:.2g} m/s or slower "
            f"as well as at {top:.3g} m/s (the slow ones with about "
            f"{2 + math.sqrt(3):.2g} times the road-wheel steer)")
    if one_speed:
        at = (f"{v_lo:.3g} m/s" if f"{v_lo:.3g}" == f"{v_hi:.3g}"
              else f"{v_lo:.3g} to {v_hi:.3g} m/s")
        return f"your log is at one speed (v_x {at}); " + slow
    if v_lo <= goal["v_low_goal"] and v_hi >= top:
        return (f"the log's speeds ({v_lo:.3g} to {v_hi:.3g} m/s) allow a correlation of "
                f"{here:.2f}: give the slow turns more of the drive (longer, or more steer)")
    return (f"no steady turns at the log's speeds ({v_lo:.3g} to {v_hi:.3g} m/s) get its "
            f"correlation below {here:.2f}; " + slow)


def _verdict(names, values, stderr, corr, log: DriveLog, vehicle: Vehicle | None = None,
             prior: Vehicle | None = None) -> tuple[tuple, str]:
    """Which estimates the log determines, and why not, in plain words.

    The K of ``vehicle`` (the identified car), or of the ``prior`` where the
    log does not determine the stiffness, sizes the advice for the steering
    ratio (:func:`ratio_correlation_bound`).
    """
    p = len(names)
    rel = np.abs(stderr) / np.maximum(np.abs(values), 1e-300)
    # an offset, a delay or a lag near 0 has no relative error: the absolute standard
    # error that determines it, and the scale it is pinned within SEPARATED_ERROR of
    scaled = {"delta_0": (1e-3, 1e-2), "T_d": (1e-2, 0.1), "tau_s": (1e-2, 0.1)}
    ok = [bool(np.isfinite(stderr[i]) and (stderr[i] < scaled[names[i]][0]
                                           if names[i] in scaled
                                           else rel[i] < RELATIVE_ERROR_LIMIT))
          for i in range(p)]
    # a pair correlated above the limit is not separated unless both are still pinned
    # within SEPARATED_ERROR (an offset: of 10 mrad)
    pinned = np.array([abs(stderr[i]) / scaled[n][1] if n in scaled else rel[i]
                       for i, n in enumerate(names)]) < SEPARATED_ERROR
    pairs = [(names[i], names[j], float(corr[i, j])) for i in range(p) for j in range(i + 1, p)
             if not np.isfinite(corr[i, j])
             or (abs(corr[i, j]) > CORRELATION_LIMIT and not (pinned[i] and pinned[j]))]
    for a, b, _ in pairs:
        ok[names.index(a)] = ok[names.index(b)] = False
    multiple = _multiple_correlation(corr)
    tied = [i for i in range(p) if p > 2 and multiple[i] > CORRELATION_LIMIT and not pinned[i]
            and not any(names[i] in (a, b) for a, b, _ in pairs)]
    for i in tied:
        ok[i] = False
    good = [n for n, o in zip(names, ok, strict=True) if o]
    stiff = [n for n in names if n in ("K", "C1", "C2")]
    if vehicle is None or not all(n in good for n in stiff):
        vehicle = prior if prior is not None else vehicle
    text = []
    if good:
        text.append(f"{' and '.join(good) if len(good) < 3 else ', '.join(good)} "
                    f"{'is' if len(good) == 1 else 'are'} determined")
    v_lo, v_hi = float(np.min(log.v_x)), float(np.max(log.v_x))
    one_speed = v_hi < 1.2 * v_lo
    for a, b, c in pairs:
        why = (f"{a} and {b} are not separated (correlation {c:+.4f})" if np.isfinite(c)
               else f"{a} and {b} are not separated (the log does not see them apart)")
        if "steering_ratio" in (a, b):
            # at one speed the curvature r / v_x and a_y = v_x r are proportional
            why += (": " if one_speed else "; ") + _ratio_advice(log, vehicle, one_speed)
        else:
            why += ("; drive a wider range of lateral accelerations (a slowly increasing "
                    "steer, or circles of several radii) and of speeds")
        text.append(why)
    for i in tied:
        others = [n for n in names if n != names[i]]
        them = " and ".join(others) if len(others) < 3 else ", ".join(others)
        why = (f"{names[i]} is not separated from {them} (multiple correlation "
               f"{multiple[i]:.4f}: a combination of them trades against it)")
        if names[i] == "steering_ratio":
            why += (": " if one_speed else "; ") + _ratio_advice(log, vehicle, one_speed)
        text.append(why)
    ratio = multiple[names.index("steering_ratio")] if "steering_ratio" in names else 0.0
    if "steering_ratio" in good and ratio > RATIO_CORRELATION_GOAL:
        text.append(f"steering_ratio still correlates {ratio:.2f} with the other estimates "
                    "(the stiffness); to separate them better, "
                    + _ratio_advice(log, vehicle, one_speed))
    for n, o in zip(names, ok, strict=True):
        if not o and not any(n in (a, b) for a, b, _ in pairs) and names.index(n) not in tied:
            text.append(f"{n} is not determined (standard error {stderr[names.index(n)]:.3g}); "
                        "drive larger steer inputs or a longer log")
    return tuple(ok), "; ".join(text)


def _identification(method, names, values, jac, resid, level, log, vehicle, prior, rms,
                    notes, units, signals: int = 0) -> Identification:
    stderr, corr, tfac, dof, _, kind = _uncertainty(jac, resid, level, signals)
    if signals:
        notes = dict(notes, covariance=kind)
    determined, verdict = _verdict(names, values, stderr, corr, log, vehicle, prior)
    return Identification(method, tuple(names), np.asarray(values, dtype=float), stderr,
                          values - tfac * stderr, values + tfac * stderr, tuple(units), corr,
                          level, dof, vehicle, prior, determined, verdict, rms, notes)


def _check_level(level) -> float:
    from .errors import check_positive

    level = check_positive("level", level, "1", IdentificationError)
    if not level < 1:
        raise IdentificationError(f"level must be in (0, 1), got {level!r}", argument="level")
    return level


# -- steady state (ISO 4138) --------------------------------------------------------------
def _quasi_steady(log: DriveLog, vehicle: Vehicle, steer, qss_fraction: float) -> np.ndarray:
    """The samples where the prior car's transient yaw rate is within a fraction of its QSS."""
    from .laziness import qss_response
    from .maneuvers import Maneuver
    from .simulation import simulate

    man = Maneuver(log.time, log.v_x, steer, name="drive log")
    sim = np.ravel(simulate(vehicle, man, timepts=log.time, outputs=["r"],
                            engine="fast").outputs)
    qss = qss_response(vehicle, man, timepts=log.time).outputs[1]
    return np.abs(sim - qss) <= qss_fraction * np.max(np.abs(qss))


def _windows(t, qs, average: float) -> list[np.ndarray]:
    """Consecutive stretches of ``average`` s within the runs of quasi-steady samples."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], qs.astype(np.int8), [0]])))
    out = []
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        k = int((t[b - 1] - t[a]) // average) if b - a > 1 else 0
        out.extend(np.array_split(np.arange(a, b), k) if k else [])
    return out


def fit_steady_state(log: DriveLog, vehicle: Vehicle, *, qss_fraction: float = 0.01,
                     average: float = 1.0, steering_ratio: float | None = None,
                     level: float = 0.95) -> Identification:
    r"""The understeer gradient, K and the steer offset from the quasi-steady parts of a log.

    The ISO 4138 data reduction on the log itself: in a steady turn
    (eqs. 1.31, 1.40) the road-wheel steer is

    .. math:: \delta = \delta_0 + l\,\frac{r}{v_x} + U\,v_x r,\qquad U = l K,

    the Ackermann steer :math:`l/R` plus the understeer gradient times the
    lateral acceleration :math:`a_y = v_x r`, plus an offset. A linear
    least-squares fit of :math:`\delta - l r / v_x` on :math:`(1, l v_x r)`
    gives :math:`\delta_0` and K. As ISO 4138 averages each steady state, the
    regression runs on averages over stretches of ``average`` seconds of
    quasi-steady samples: the yaw rate's noise is on both sides (in
    :math:`l r / v_x` and in :math:`v_x r`), which biases a per-sample fit
    by :math:`-\sigma_r^2 / \mathrm{var}(v_x r)` (3 % on a 2 mrad/s noise);
    the average divides that by the samples in it. The intervals are from the
    scatter of the stretches about the line, so they hold what is left of
    the lag too. With a steering-wheel log of unknown
    ratio :math:`i_s` the wheel angle is :math:`i_s \delta`, and the fit of
    :math:`(1, r/v_x, v_x r)` gives :math:`i_s = c_1 / l`, :math:`K = c_2 /
    c_1`; the two columns are proportional at one speed, so only a spread of
    speeds separates the ratio from K (the verdict says so).

    Quasi-steady are the samples where the prior car, driven through the
    log's inputs, has a yaw rate within ``qss_fraction`` of its peak
    quasi-steady yaw rate of the quasi-steady state (the chapter's laziness,
    ``rel`` of :func:`lazyveh_ctrl.compare_qss`): the prior's lag times
    decide, and they change little with its stiffnesses.

    With a logged side slip (``v_y`` or ``beta``), the steady slip
    :math:`\beta = a_2 r / v_x - m a_1 v_x r / (l C_2)` gives C2 too
    (a second regression); then K gives C1. Without it the identified car
    keeps the prior's C2 and takes K on C1.

    Parameters
    ----------
    log : DriveLog
    vehicle : Vehicle
        The prior car: its geometry (l, a1, a2, m) is known, its
        stiffnesses are the starting guess.
    qss_fraction : float
        The laziness bound of a quasi-steady sample (default 0.01).
    average : float
        Length of the stretches of quasi-steady samples averaged into one
        steady point [s] (default 1.0); a run shorter than it is not used.
    steering_ratio : float, optional
        A steering-wheel log's known ratio; None fits it.
    level : float
        Confidence level of the intervals (default 0.95).

    Returns
    -------
    Identification
        ``names`` ``('K', 'delta_0')``, with ``'steering_ratio'`` for a
        steering-wheel log of unknown ratio, with ``'C2'`` where the slip is
        logged; ``notes`` hold the understeer gradient [rad/(m/s^2)] and
        [deg/g], and the quasi-steady samples used.

    Raises
    ------
    IdentificationError
        Straight driving only, or too few quasi-steady stretches (an
        identified car outside the plausible ranges is no error: its
        ``vehicle`` is None, and :func:`vehicle_toml` refuses it).
    """
    from .core.model import GRAVITY
    from .errors import check_positive

    qss_fraction = check_positive("qss_fraction", qss_fraction, "1", IdentificationError)
    average = check_positive("average", average, "s", IdentificationError)
    level = _check_level(level)
    fit_ratio = log.delta is None and steering_ratio is None
    if steering_ratio is not None:
        steering_ratio = check_positive("steering_ratio", steering_ratio, "1",
                                        IdentificationError)
    steer = log.delta if log.delta is not None else (
        log.steering_wheel_angle / (steering_ratio or 1.0))  # the selection is scale-free
    _check_turning(log)
    qs = _quasi_steady(log, vehicle, steer, qss_fraction)
    windows = _windows(log.time, qs, average)
    n_par = 3 if fit_ratio else 2
    if len(windows) < n_par + 2:
        raise IdentificationError(
            f"{log.source}: {len(windows)} quasi-steady stretches of {average:g} s (transient "
            f"within qss_fraction = {qss_fraction:g} of the QSS), fewer than the {n_par + 2} "
            "the fit needs; hold the steer longer (ISO 4138: steady circles) or raise "
            "qss_fraction", mentions=("qss_fraction",))
    v = log.v_x
    ell = vehicle.wheelbase

    def mean(x):
        return np.array([np.mean(x[w]) for w in windows])

    # averages of the regressors per stretch (ISO 4138 averages each steady point): the
    # noise of r sits on both sides of the regression, and an average takes its bias
    # (-sigma_r^2 / var(v_x r), a few % per sample) down by the samples averaged
    kappa, a_y = mean(log.r / v), mean(v * log.r)
    if fit_ratio:
        y = mean(log.steering_wheel_angle)
        X = np.column_stack([np.ones_like(kappa), kappa, a_y])
    else:
        y = mean(steer) - ell * kappa
        X = np.column_stack([np.ones_like(kappa), ell * a_y])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    resid = y - X @ coef
    if fit_ratio:
        # (c0, c1, c2) -> (K, delta_0, i_s): the delta method through the map's Jacobian
        c0, c1, c2 = coef
        values = np.array([c2 / c1, c0 / c1 * ell, c1 / ell])
        dmap = np.array([[0.0, -c2 / c1**2, 1 / c1],
                         [ell / c1, -c0 * ell / c1**2, 0.0],
                         [0.0, 1 / ell, 0.0]])
        jac = X @ np.linalg.pinv(dmap)
        names, units = ["K", "delta_0", "steering_ratio"], ["s^2/m^2", "rad", "1"]
    else:
        values = np.array([coef[1], coef[0]])
        jac = X[:, ::-1]
        names, units = ["K", "delta_0"], ["s^2/m^2", "rad"]
    K = float(values[0])
    slip = log.v_y / log.v_x if log.v_y is not None else log.beta
    c2 = vehicle.cornering_stiffness_rear
    notes = {"log": log.source, "quasi_steady_samples": int(qs.sum()),
             "stretches": len(windows), "average": average, "samples": int(log.time.size),
             "qss_fraction": qss_fraction,
             "understeer_gradient": K * ell, "understeer_gradient_unit": "rad/(m/s^2)",
             "understeer_gradient_deg_per_g": math.degrees(K * ell) * GRAVITY}
    steer_resid = {"steer": float(np.sqrt(np.mean(resid**2)))}
    if slip is not None:
        yb = mean(slip) - vehicle.a2 * kappa
        Xb = np.column_stack([np.ones_like(kappa), a_y])
        cb, *_ = np.linalg.lstsq(Xb, yb, rcond=None)
        rb = yb - Xb @ cb
        if cb[1] >= 0:
            raise IdentificationError(
                f"{log.source}: the steady side slip does not fall with a_y (slope "
                f"{cb[1]:.3g} rad/(m/s^2)): no positive C2 gives it; check the sign of the "
                "v_y or beta column")
        c2 = -vehicle.mass * vehicle.a1 / (ell * cb[1])
        # C2 = -m a1 / (l b): its Jacobian column, on its own regression (independent noise)
        sb, _, tb, _, _, _ = _uncertainty(Xb, rb, level)
        se_c2 = abs(c2 / cb[1]) * sb[1]
        notes["C2_from_side_slip"] = True
        steer_resid["slip"] = float(np.sqrt(np.mean(rb**2)))
    c1_den = K * ell**2 / vehicle.mass + vehicle.a1 / c2
    car, why = _steady_car(log, vehicle, c1_den, c2)
    if car is None:
        notes["no_vehicle"] = why
    ident = _identification("steady", names, values, jac, resid, level, log, car, vehicle,
                            steer_resid, notes, units)
    if slip is None:
        return ident
    return _with_estimate(ident, "C2", c2, se_c2, tb, "N/rad", log)


def _identified_labels(log: DriveLog, prior: Vehicle) -> dict:
    return {"name": f"{prior.name or 'vehicle'}-identified",
            "source": f"identified from {log.source} (lazyveh_ctrl.identify), prior "
                      f"{prior.name or 'vehicle'}"}


def _steady_car(log, vehicle, c1_den, c2) -> tuple[Vehicle | None, str]:
    """The car of a steady fit, or None and why there is none."""
    from .errors import VehicleParameterError

    if not c1_den > 0:
        return None, (f"the fitted K with C2 = {c2:.6g} N/rad needs a negative front "
                      "stiffness: the log is not of this car's geometry (a1, a2, mass), or "
                      "does not determine K")
    try:
        return vehicle.replace(cornering_stiffness_front=vehicle.a2 / c1_den,
                               cornering_stiffness_rear=c2,
                               **_identified_labels(log, vehicle)), ""
    except VehicleParameterError as exc:
        return None, f"the identified car is not plausible: {exc}"


def _with_estimate(ident: Identification, name, value, se, tfac, unit, log) -> Identification:
    p = len(ident.names) + 1
    corr = np.eye(p)
    corr[:-1, :-1] = ident.correlation
    names = ident.names + (name,)
    values = np.append(ident.values, value)
    stderr = np.append(ident.stderr, se)
    determined, verdict = _verdict(names, values, stderr, corr, log, ident.vehicle,
                                   ident.prior)
    return dataclasses.replace(
        ident, names=names, values=values, stderr=stderr,
        low=np.append(ident.low, value - tfac * se), high=np.append(ident.high, value + tfac * se),
        units=ident.units + (unit,), correlation=corr, determined=determined, verdict=verdict)


# -- transient (output error) ---------------------------------------------------------
def _check_fit_names(fit, log: DriveLog, steering_ratio) -> tuple[str, ...]:
    if isinstance(fit, str):
        fit = [f.strip() for f in fit.split(",") if f.strip()]
    names = tuple(fit)
    for n in names:
        check_option("fit", n, FIT_PARAMETERS)
    if not names or len(set(names)) != len(names):
        raise IdentificationError(f"fit must name distinct parameters of "
                                  f"{', '.join(FIT_PARAMETERS)}, got {list(names)!r}",
                                  argument="fit")
    if "steering_ratio" in names and log.delta is not None:
        raise IdentificationError("fit: 'steering_ratio' needs a steering_wheel_angle log; this "
                                  "log has the road-wheel delta", argument="fit")
    if log.delta is None and steering_ratio is None and "steering_ratio" not in names:
        raise IdentificationError(
            "steering_ratio is needed for a log of steering_wheel_angle [rad]: give it or add "
            "'steering_ratio' to fit", argument="steering_ratio")
    return names


class _Model:
    """The log's outputs of the plant at parameter vectors: batches on the fast engine."""

    def __init__(self, log: DriveLog, prior: Vehicle, names, steering_ratio):
        self.log, self.prior, self.names = log, prior, names
        self.ratio = steering_ratio
        self.signals = tuple(log.measured)
        self.y = np.array([log.measured[s] for s in self.signals])
        # the noise of each signal from its second differences (white noise: var 6 s^2),
        # robust (MAD) against the kinks of the signal itself
        d2 = np.diff(self.y, 2, axis=1)
        mad = np.median(np.abs(d2 - np.median(d2, axis=1, keepdims=True)), axis=1)
        floor = 1e-9 * np.max(np.abs(self.y), axis=1) + 1e-15
        self.sigma = np.maximum(1.4826 * mad / math.sqrt(6.0), floor)
        self._outputs, self._jac = {}, None  # the last runs and Jacobian, by theta

    def start(self):
        out = []
        for n in self.names:
            field = FIT_PARAMETERS[n][0]
            out.append(getattr(self.prior, field) if field else
                       (self.ratio or 16.0) if n == "steering_ratio" else
                       self.prior.actuator.T_d if n == "T_d" else
                       self.prior.actuator.tau_s if n == "tau_s" else 0.0)
        return np.array(out, dtype=float)

    def scale(self):
        absolute = {"delta_0": 1e-3, "T_d": 1e-2, "tau_s": 1e-2}  # these start at 0
        return np.array([absolute[n] if n in absolute else abs(x)
                         for n, x in zip(self.names, self.start(), strict=True)])

    def bounds(self):
        lo, hi = [], []
        for n in self.names:
            field = FIT_PARAMETERS[n][0]
            a, b = (PARAMETER_RANGES[field] if field else STEERING_RATIO_RANGE
                    if n == "steering_ratio" else (0.0, MAX_DELAY) if n == "T_d"
                    else (0.0, MAX_LAG) if n == "tau_s"
                    else (-MAX_ROAD_STEER / 4, MAX_ROAD_STEER / 4))
            lo.append(a)
            hi.append(b)
        return np.array(lo), np.array(hi)

    def split(self, theta):
        fields = {FIT_PARAMETERS[n][0]: float(x) for n, x in zip(self.names, theta, strict=True)
                  if FIT_PARAMETERS[n][0]}
        extra = {n: float(x) for n, x in zip(self.names, theta, strict=True)
                 if not FIT_PARAMETERS[n][0]}
        return fields, {"delta_0": extra.get("delta_0", 0.0),
                        "steering_ratio": extra.get("steering_ratio", self.ratio),
                        "T_d": extra.get("T_d", 0.0), "tau_s": extra.get("tau_s", 0.0)}

    def car(self, theta) -> Vehicle:
        fields, extra = self.split(theta)
        car = self.prior.replace(**fields)
        # (a difference step below 0 shifts the steer only: the run has no actuator)
        act = {k: max(extra[k], 0.0) for k in ("T_d", "tau_s") if k in self.names}
        if act:
            car = car.replace(actuator=dataclasses.replace(car.actuator, **act))
        return car

    def steer(self, theta):
        return self.log.road_steer(**self.split(theta)[1])

    def run(self, thetas) -> np.ndarray:
        """Outputs (batch, signal, time) at each row of ``thetas``."""
        from .errors import DivergenceError
        from .maneuvers import Maneuver
        from .simulation import simulate

        cars = [self.car(th) for th in thetas]
        if any(FIT_PARAMETERS[n][0] is None for n in self.names):
            mans = [Maneuver(self.log.time, self.log.v_x, self.steer(th)) for th in thetas]
        else:
            mans = [Maneuver(self.log.time, self.log.v_x, self.steer(thetas[0]))]
        try:
            resp = simulate(cars, mans, timepts=self.log.time, engine="fast",
                            outputs=list(self.signals))
        except (LazyVehError, DivergenceError) as exc:
            raise IdentificationError(
                f"{self.log.source}: the fit reached a car the plant cannot run "
                f"({self._text(thetas[0])}): {exc}") from None
        return np.moveaxis(np.asarray(resp.outputs), 0, 1)

    def _text(self, theta) -> str:
        return ", ".join(f"{n} = {x:.6g}" for n, x in zip(self.names, theta, strict=True))

    def residual(self, out) -> np.ndarray:
        return ((out - self.y) / self.sigma[:, None]).ravel()

    def steps(self, theta):
        names = np.array(self.names)
        # T_d: far below a sample, so that the delayed steer stays on one linear piece
        return np.where(names == "delta_0", 1e-7, np.where(
            (names == "T_d") | (names == "tau_s"), 1e-6, 1e-6 * np.abs(theta)))

    def output(self, theta) -> np.ndarray:
        """Outputs (signal, time) at ``theta``: one run, or the last run at that ``theta``."""
        key = np.asarray(theta, dtype=float).tobytes()
        if key not in self._outputs:
            if len(self._outputs) >= 4:
                self._outputs.pop(next(iter(self._outputs)))
            self._outputs[key] = self.run(np.asarray(theta, dtype=float)[None])[0]
        return self._outputs[key]

    def jacobian(self, theta, central: bool = True) -> np.ndarray:
        """d(weighted residual)/d(theta) by finite differences, in one batch run.

        Central differences; a parameter whose backward step would cross its
        lower bound 0 (a lag ``tau_s`` near 0: no lag below it) takes the
        one-sided second-order difference :math:`(-3 f_0 + 4 f_1 - f_2) / 2h`.
        ``central=False``: forward differences :math:`(f_1 - f_0) / h` (half the
        runs; the fit's steps, whose Jacobian only steers the iteration). The
        unperturbed run is the one the residual made at ``theta`` (or one more),
        and the Jacobian at a ``theta`` seen last is not computed again.
        """
        theta = np.asarray(theta, dtype=float)
        key = (theta.tobytes(), central)
        if self._jac is not None and self._jac[0] == key:
            return self._jac[1]
        h = self.steps(theta)
        lower = self.bounds()[0]
        one_sided = (np.array([n == "tau_s" for n in self.names]) & (theta - h < lower))
        pattern = [(1.0,) if not central else (1.0, 2.0) if one_sided[i] else (1.0, -1.0)
                   for i in range(theta.size)]
        rows = []
        for i, steps in enumerate(pattern):
            for s in steps:
                th = theta.copy()
                th[i] += s * h[i]
                rows.append(th)
        out = iter(self.run(np.array(rows)))
        center = self.output(theta)
        cols = []
        for i, steps in enumerate(pattern):
            f = [next(out) for _ in steps]
            d = ((f[0] - center) * 2.0 if len(f) == 1 else
                 (4.0 * f[0] - 3.0 * center - f[1]) if one_sided[i] else f[0] - f[1])
            cols.append(d / (2 * h[i]) / self.sigma[:, None])
        jac = np.column_stack([c.ravel() for c in cols])
        self._jac = (key, jac)
        return jac

    def sensitivities(self, theta) -> np.ndarray:
        """d(outputs)/d(theta), shape (p, signal, time), unweighted (for the check)."""
        return self.jacobian(theta).T.reshape(theta.size, len(self.signals), -1) \
            * self.sigma[None, :, None]


def fit_transient(log: DriveLog, vehicle: Vehicle, *, fit=("C1", "C2"),
                  steering_ratio: float | None = None, level: float = 0.95,
                  max_nfev: int = 30) -> Identification:
    r"""Output-error fit of the linear plant (1.14) to a log: C1, C2 and more, with intervals.

    The log's ``v_x(t)`` and steer drive the plant on the fast engine
    (:func:`lazyveh_ctrl.simulate`, linear between samples, from the steady
    state at the first sample); :func:`scipy.optimize.least_squares` (TRF,
    within the plausible ranges) minimises the sum over the logged signals
    (``r``, and ``a_y``, ``v_y`` or ``beta``) of the squared residuals, each
    signal weighted by its noise level (estimated from its second
    differences, a robust MAD). The Jacobian is from finite differences
    (relative step 1e-6, the perturbed cars in one batch run): forward ones
    to steer the iteration (p runs), central ones at the solution for the
    covariance (2p runs), checked against the variational equations by
    :func:`variational_sensitivities`.

    The covariance of the estimates is :math:`s^2 (J^T J)^{-1}` with the
    residual variance :math:`s^2 = |e|^2 / (N - p)`; where a signal's
    residuals are autocorrelated (lag 1 above
    :data:`AUTOCORRELATION_SIGMAS` / sqrt(N): a quantised steer, a model
    error) the Newey-West sandwich instead (``notes['covariance']`` names
    it). The intervals are Student t at ``level``.

    Parameters
    ----------
    log : DriveLog
    vehicle : Vehicle
        The prior car: the starting point, and every field not fitted.
    fit : sequence of str or str
        Names of :data:`FIT_PARAMETERS` (``"C1,C2"`` as one string too):
        ``C1``, ``C2`` [N/rad], ``I_z`` [kg m^2], ``delta_0`` [rad] (the
        steer at which the car drives straight), ``steering_ratio`` (a
        steering-wheel log), ``T_d`` [s] (the steering system's delay: the
        wheels follow the logged steer ``T_d`` late, within 0 to
        :data:`MAX_DELAY`), ``tau_s`` [s] (its first-order lag, within 0 to
        :data:`MAX_LAG`: the wheels follow the logged steer through
        :func:`lagged`, exact at the samples and linear between them); the
        identified car carries both in its
        :class:`~lazyveh_ctrl.actuator.Actuator`. The log's steer is taken
        as the command of the prior's actuator only for what is fitted: an
        unfitted delay or lag is 0 (the log's ``delta`` is the road-wheel
        steer).
    steering_ratio : float, optional
        A steering-wheel log's ratio (its start value if fitted; default 16).
    level : float
        Confidence level (default 0.95).
    max_nfev : int
        Most residual evaluations of the fit (default 30).

    Returns
    -------
    Identification
        ``notes`` hold the cost, the evaluations, the signals compared and
        their noise levels.

    Raises
    ------
    IdentificationError
        Straight driving only; a fit that did not converge within
        ``max_nfev`` (the message gives the last cost; no vehicle); a
        parameter vector the plant cannot run (above the critical speed).
    """
    from scipy.optimize import least_squares

    level = _check_level(level)
    names = _check_fit_names(fit, log, steering_ratio)
    if steering_ratio is not None:
        from .errors import check_positive

        steering_ratio = check_positive("steering_ratio", steering_ratio, "1",
                                        IdentificationError)
    if isinstance(max_nfev, bool) or not isinstance(max_nfev, int) or max_nfev < 1:
        raise IdentificationError(f"max_nfev must be an integer >= 1, got {max_nfev!r}",
                                  argument="max_nfev")
    model = _Model(log, vehicle, names, steering_ratio)
    _check_turning(log)

    def fun(theta):
        return model.residual(model.output(theta))

    lo, hi = model.bounds()
    x0 = np.clip(model.start(), lo, hi)
    res = least_squares(fun, x0, jac=lambda th: model.jacobian(th, central=False),
                        bounds=(lo, hi),
                        x_scale=model.scale(), method="trf", max_nfev=max_nfev,
                        xtol=1e-9, ftol=1e-10, gtol=1e-9)
    if res.status <= 0:
        raise IdentificationError(
            f"{log.source}: the transient fit did not converge in {res.nfev} evaluations "
            f"(max_nfev = {max_nfev}; last cost {res.cost:.6g}: {res.message}); no vehicle "
            "is returned: fit fewer parameters or give a closer prior", mentions=("max_nfev",))
    theta = res.x
    jac = model.jacobian(theta)
    out = model.output(theta)
    resid = model.residual(out)
    rms = {s: float(np.sqrt(np.mean((out[k] - model.y[k]) ** 2)))
           for k, s in enumerate(model.signals)}
    notes = {"log": log.source, "steering_ratio": steering_ratio,
             "cost": float(0.5 * resid @ resid), "nfev": int(res.nfev),
             "njev": int(res.njev),
             "signals": list(model.signals),
             "noise": dict(zip(model.signals, model.sigma.tolist(), strict=True)),
             "samples": int(log.time.size), "at_bound": [n for n, a in
                                                        zip(names, res.active_mask, strict=True)
                                                        if a]}
    try:
        car = model.car(theta).replace(**_identified_labels(log, vehicle))
    except LazyVehError as exc:
        raise IdentificationError(f"{log.source}: the identified car is not plausible: "
                                  f"{exc}") from None
    units = [FIT_PARAMETERS[n][1] for n in names]
    return _identification("transient", names, theta, jac, resid, level, log, car, vehicle,
                           rms, notes, units, signals=len(model.signals))


def variational_sensitivities(log: DriveLog, vehicle: Vehicle, fit=("C1", "C2"), *,
                              steering_ratio: float | None = None, rtol: float = 1e-10
                              ) -> dict[str, np.ndarray]:
    r"""d(outputs)/d(parameters) from the variational equations, and from finite differences.

    For the plant :math:`\dot x = A(p, v_x) x + B(p, v_x) \delta` (eq. 1.14)
    the sensitivity :math:`S_i = \partial x / \partial p_i` obeys

    .. math:: \dot S_i = A S_i + \frac{\partial A}{\partial p_i} x
              + \frac{\partial B}{\partial p_i} \delta + B \frac{\partial \delta}{\partial p_i},

    from the sensitivity of the initial steady state :math:`x_0 = -A^{-1} B
    \delta(0)`. Integrated here with :func:`scipy.integrate.solve_ivp`
    (DOP853, restarted at the inputs' kinks), independent of the fast
    engine; the matrix derivatives by central differences of
    :func:`lazyveh_ctrl.core.model.state_matrices` (exact for C1, C2, which
    enter linearly). The outputs' sensitivities follow from eq. (1.69)
    (``a_y``) and :math:`\beta = v_y / v_x`.

    Returns
    -------
    dict
        ``"variational"`` and ``"finite_difference"`` (the fit's Jacobian),
        each of shape (parameter, signal, time) in the signals' units per
        the parameters' units, and ``"signals"``.
    """
    from .core.integrate import input_kinks, solve_ivp_pieces
    from .core.model import lateral_acceleration, state_matrices

    names = _check_fit_names(fit, log, steering_ratio)
    model = _Model(log, vehicle, names, steering_ratio)
    theta = model.start()
    h = model.steps(theta)
    p = theta.size
    t, v = log.time, log.v_x
    steer = model.steer(theta)
    dsteer = []
    for i in range(p):
        up, dn = theta.copy(), theta.copy()
        up[i] += h[i]
        dn[i] -= h[i]
        dsteer.append((model.steer(up) - model.steer(dn)) / (2 * h[i]))
    params = model.car(theta).params
    dparams = []
    for i in range(p):
        up, dn = theta.copy(), theta.copy()
        up[i] += h[i]
        dn[i] -= h[i]
        dparams.append((model.car(up).params - model.car(dn).params) / (2 * h[i]))

    # the parameter rows p +- h_i dp_i, for the matrix derivatives by central differences
    shifted = np.concatenate([params + h[:, None] * np.array(dparams),
                              params - h[:, None] * np.array(dparams)])

    def derivatives(vv):
        """A, B and dA/dp_i, dB/dp_i at the speed ``vv``."""
        a, b = state_matrices(params, vv)
        sa, sb = state_matrices(shifted, vv)
        return (a, b, (sa[:p] - sa[p:]) / (2 * h[:, None, None]),
                (sb[:p] - sb[p:]) / (2 * h[:, None]))

    def rhs(time, z, tk, vk, dk, dsk):
        a, b, da, db = derivatives(np.interp(time, tk, vk))
        d = np.interp(time, tk, dk)
        dd = np.array([np.interp(time, tk, row) for row in dsk])
        x, s = z[:2], z[2:].reshape(p, 2)
        ds_ = s @ a.T + da @ x + db * d + np.outer(dd, b)
        return np.concatenate([a @ x + b * d, ds_.ravel()])

    a0, b0, da0, db0 = derivatives(v[0])
    x0 = -np.linalg.solve(a0, b0 * steer[0])
    z0 = [x0] + [-np.linalg.solve(a0, da0[i] @ x0 + db0[i] * steer[0] + b0 * dsteer[i][0])
                 for i in range(p)]
    ds = np.array(dsteer)
    z = solve_ivp_pieces(rhs, t, input_kinks(t, v, steer, *ds), np.concatenate(z0),
                         lambda a, b: (t[a:b + 1], v[a:b + 1], steer[a:b + 1], ds[:, a:b + 1]),
                         on_event=lambda time, x: RuntimeError(f"diverged at {time}"),
                         events=None, rtol=rtol, atol=1e-14)
    x = z[:2]
    var = np.empty((p, len(model.signals), t.size))
    for i in range(p):
        s = z[2 + 2 * i: 4 + 2 * i]
        pu, pd = params + h[i] * dparams[i], params - h[i] * dparams[i]
        for k, sig in enumerate(model.signals):
            if sig == "r":
                var[i, k] = s[1]
            elif sig == "v_y":
                var[i, k] = s[0]
            elif sig == "beta":
                var[i, k] = s[0] / v
            else:  # a_y, eq. (1.69): linear in (v_y, r, delta)
                direct = (lateral_acceleration(pu, v, x[0], x[1], steer)
                          - lateral_acceleration(pd, v, x[0], x[1], steer)) / (2 * h[i])
                var[i, k] = direct + lateral_acceleration(params, v, s[0], s[1], ds[i])
    return {"variational": var, "finite_difference": model.sensitivities(theta),
            "signals": model.signals}


def model_outputs(log: DriveLog, vehicle: Vehicle, *, steering_ratio: float | None = None,
                  delta_0: float = 0.0, T_d: float = 0.0,
                  tau_s: float = 0.0) -> dict[str, np.ndarray]:
    """The logged signals (:attr:`DriveLog.measured`) of ``vehicle`` driven through the log.

    The fast engine on the log's speed and road-wheel steer
    (:meth:`DriveLog.road_steer`), from the steady state at the first sample,
    as :func:`fit_transient` runs it.
    """
    from .maneuvers import Maneuver
    from .simulation import simulate

    man = Maneuver(log.time, log.v_x, log.road_steer(steering_ratio, delta_0, T_d, tau_s))
    names = list(log.measured)
    out = simulate(vehicle, man, timepts=log.time, outputs=names, engine="fast").outputs
    return dict(zip(names, np.atleast_2d(out), strict=True))


#: Noise levels :func:`plan_experiment` assumes by default (one standard deviation
#: of white noise per sample): a yaw-rate gyro of 0.1 deg/s, an accelerometer of
#: 0.05 m/s^2.
PLAN_NOISE = {"r": math.radians(0.1), "a_y": 0.05}


def planned_drive(speeds, *, steer=0.03, duration=20.0, period: float = 4.0,
                  knot: float = 0.25) -> list:
    r"""A candidate drive for :func:`plan_experiment`: a steer sine at each speed in turn.

    Left and right turns alike (the offset apart from the rest), at constant
    speed, one :class:`~lazyveh_ctrl.maneuvers.Maneuver` per speed.

    Parameters
    ----------
    speeds : sequence of float
        The speeds [m/s], each > 0.
    steer : float or sequence of float
        Road-wheel steer amplitude at each speed [rad] (one value: all), > 0
        and at most :data:`MAX_ROAD_STEER`; slow turns need more
        (:func:`ratio_correlation_bound`).
    duration : float or sequence of float
        Time at each speed [s] (one value: all), > 0.
    period : float
        Period of the sine [s], > 0.
    knot : float
        Sample time of the steer [s] (linear between samples), > 0.

    Returns
    -------
    list of Maneuver

    Examples
    --------
    >>> drive = planned_drive([3.0, 30.0], steer=[0.2, 0.03], duration=[20.0, 10.0])
    >>> [(float(m.v_x[0]), round(float(m.delta.max()), 3)) for m in drive]
    [(3.0, 0.2), (30.0, 0.03)]
    """
    from .errors import check_positive
    from .maneuvers import Maneuver

    speeds = [check_positive("speeds", v, "m/s", IdentificationError)
              for v in np.atleast_1d(np.asarray(speeds, dtype=float)).tolist()]
    if not speeds:
        raise IdentificationError("speeds must name at least one speed [m/s], got none",
                                  argument="speeds")

    def each(name, value, unit):
        vals = np.atleast_1d(np.asarray(value, dtype=float)).tolist()
        if len(vals) not in (1, len(speeds)):
            raise IdentificationError(f"{name} must be one value or one per speed "
                                      f"({len(speeds)}), got {len(vals)}", argument=name)
        vals = [check_positive(name, x, unit, IdentificationError) for x in vals]
        return vals * len(speeds) if len(vals) == 1 else vals

    steers, durations = each("steer", steer, "rad"), each("duration", duration, "s")
    for a in steers:
        if a > MAX_ROAD_STEER:
            raise IdentificationError(
                f"steer must be at most {MAX_ROAD_STEER:g} rad ({math.degrees(MAX_ROAD_STEER):.4g}"
                f" deg: a road-wheel steer), got {a:.6g} rad ({math.degrees(a):.6g} deg)",
                argument="steer")
    period = check_positive("period", period, "s", IdentificationError)
    knot = check_positive("knot", knot, "s", IdentificationError)
    out = []
    for v, a, d in zip(speeds, steers, durations, strict=True):
        tk = np.arange(0.0, d + knot / 2, knot)
        out.append(Maneuver(tk, np.full(tk.size, v), a * np.sin(2 * np.pi * tk / period),
                            name=f"sine {a:g} rad at {v:g} m/s"))
    return out


def plan_experiment(vehicle: Vehicle, maneuvers, *, fit=("C1", "C2"), noise=None,
                    dt: float = 0.05, steering_ratio: float | None = None,
                    level: float = 0.95) -> Identification:
    r"""The intervals a transient fit would give from a planned drive, before driving it.

    The Fisher information of the output-error model at the prior car:
    each maneuver is simulated on a ``dt`` grid, the Jacobian of the
    weighted outputs is taken as :func:`fit_transient` takes it (central
    differences on the fast engine), and the expected covariance is
    :math:`(\sum_k J_k^T J_k)^{-1}` with each signal weighted by its noise
    level (the Cramer-Rao bound of an unbiased fit). A parameter pair the
    drive cannot separate shows as a correlation near 1 and a verdict
    saying so.

    Parameters
    ----------
    vehicle : Vehicle
        The prior car (the expected truth).
    maneuvers : Maneuver or sequence of Maneuver
        The candidate drive (:class:`lazyveh_ctrl.maneuvers.Maneuver`: speed
        and steer histories).
    fit : sequence of str or str
        As :func:`fit_transient`.
    noise : dict, optional
        One standard deviation of the white noise on each logged signal
        (``{"r": ..., "a_y": ...}``, SI units; ``v_y`` or ``beta`` too);
        the signals named are the ones logged. Default :data:`PLAN_NOISE`.
    dt : float
        Sample time of the log [s] (default 0.05).
    steering_ratio : float, optional
        With ``'steering_ratio'`` in ``fit``: the log holds the
        steering-wheel angle, this ratio times the steer (default 16).
    level : float
        Confidence level of the expected intervals.

    Returns
    -------
    Identification
        ``method`` ``'plan'``: ``values`` the prior's, ``stderr`` and the
        intervals expected, the expected correlation and verdict;
        ``notes['samples']``, and with the steering ratio fitted
        ``notes['ratio_correlation_bound']`` (:func:`ratio_correlation_bound`
        of the drive's lowest and highest speed).
    """
    from .errors import check_positive
    from .maneuvers import Maneuver
    from .simulation import simulate

    level = _check_level(level)
    dt = check_positive("dt", dt, "s", IdentificationError)
    noise = dict(PLAN_NOISE if noise is None else noise)
    for name, sigma in noise.items():
        if name not in ("r", "a_y", "v_y", "beta"):
            raise IdentificationError(f"noise must name logged signals of r, a_y, v_y, beta; "
                                      f"got {name!r}", argument="noise")
        check_positive(f"noise[{name!r}]", sigma, LOG_UNITS[name], IdentificationError)
    if "r" not in noise:
        raise IdentificationError("noise must give the yaw rate's, 'r' [rad/s] (every log "
                                  "holds it)", argument="noise")
    mans = [maneuvers] if isinstance(maneuvers, Maneuver) else list(maneuvers)
    wheel = "steering_ratio" in (fit.split(",") if isinstance(fit, str) else fit)
    ratio = (steering_ratio or 16.0) if wheel else None
    blocks, speeds, n = [], [], 0
    names = None
    for man in mans:
        t = np.arange(man.time[0], man.time[-1] + dt / 2, dt)
        run = simulate(vehicle, man, timepts=t, outputs=["r", "a_y", "v_y", "beta"])
        out = dict(zip(("r", "a_y", "v_y", "beta"), run.outputs, strict=True))
        v_x, delta = man.inputs(t)
        log = DriveLog(time=t, v_x=v_x, r=out["r"],
                       delta=None if wheel else delta,
                       steering_wheel_angle=ratio * delta if wheel else None,
                       **{k: out[k] for k in ("a_y", "v_y", "beta") if k in noise},
                       source="planned drive")
        names = _check_fit_names(fit, log, ratio)
        model = _Model(log, vehicle, names, ratio)
        model.sigma = np.array([noise[s] for s in model.signals], dtype=float)
        blocks.append(model.jacobian(model.start()))
        speeds.append(v_x)
        n += t.size
    jac = np.vstack(blocks)
    values = _Model(log, vehicle, names, ratio).start()
    # s^2 = 1: the weights are the noise levels themselves (resid of unit variance)
    resid = np.ones(jac.shape[0]) * math.sqrt(max(jac.shape[0] - jac.shape[1], 1)
                                              / jac.shape[0])
    drive = DriveLog(time=np.arange(n, dtype=float), v_x=np.concatenate(speeds),
                     r=np.zeros(n), delta=np.zeros(n), source="planned drive")
    notes = {"log": "planned drive", "samples": n, "noise": noise}
    if "steering_ratio" in names:
        v_all = np.concatenate(speeds)
        notes["ratio_correlation_bound"] = ratio_correlation_bound(
            vehicle, float(np.min(v_all)), float(np.max(v_all)))["correlation"]
    return _identification("plan", names, values, jac, resid, level, drive, vehicle, vehicle,
                           {}, notes, [FIT_PARAMETERS[k][1] for k in names])


# -- the vehicle file -------------------------------------------------------------------
def _toml_string(text: str) -> str:
    import json

    return json.dumps(text, ensure_ascii=False)


def vehicle_toml(ident: Identification) -> str:
    """The identified car as a vehicle file (docs/file_formats.rst), estimates in comments.

    The file holds the ``[vehicle]`` table (and the prior's ``[tire]`` and
    ``[actuator]`` tables if they are not the defaults), so that
    :meth:`lazyveh_ctrl.Vehicle.from_toml` reads it back as
    :attr:`Identification.vehicle`; a comment block above it lists each
    estimate with its standard error, interval and verdict.
    """
    from .actuator import Actuator
    from .core.conventions import PARAMETER_UNITS
    from .tires import Tire

    car = ident.vehicle
    if car is None:
        raise IdentificationError(f"{ident.notes['log']}: no vehicle file: "
                                  f"{ident.notes['no_vehicle']}; verdict: {ident.verdict}")
    pct = f"{ident.level:.0%}"
    lines = [f"# Identified by lazyveh_ctrl.identify ({ident.method} fit) from "
             f"{ident.notes['log']}",
             f"# estimate, standard error and {pct} interval (dof {ident.dof}):"]
    for n, val, se, lo, hi, u, d in zip(ident.names, ident.values, ident.stderr, ident.low,
                                        ident.high, ident.units, ident.determined, strict=True):
        lines.append(f"#   {n} = {val:.6g} {u} +- {se:.3g} ({pct}: {lo:.6g} .. {hi:.6g})"
                     f"{'' if d else '  NOT DETERMINED'}")
    lines.append(f"# verdict: {ident.verdict}")
    lines.append("[vehicle]")
    for key in ("name", "source"):
        if getattr(car, key):
            lines.append(f"{key} = {_toml_string(getattr(car, key))}")
    for field, unit in PARAMETER_UNITS.items():
        lines.append(f"{field} = {float(getattr(car, field))!r}  # {unit}")
    for table, obj, default in (("tire", car.tire, Tire()), ("actuator", car.actuator,
                                                             Actuator())):
        if obj != default:
            lines.append(f"[{table}]")
            for key, val in dataclasses.asdict(obj).items():
                if val is None:
                    continue
                lines.append(f"{key} = {_toml_string(val) if isinstance(val, str) else repr(val)}")
    return "\n".join(lines) + "\n"
