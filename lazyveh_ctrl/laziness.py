r"""How lazy is a vehicle: transient against quasi-steady-state (QSS) responses.

The QSS response is the steady state at the instantaneous inputs,
:math:`y_{qss}(t) = S(v_x(t))\,\delta(t)` (Sect. 1.3). The transient follows
it with an error; for slowly varying inputs the error is predicted to first
order by the adiabatic correction

.. math::

    x(t) \approx x_{ss}(t) + A(t)^{-1}\dot x_{ss}(t),

which for a steer ramp of rate :math:`\rho` at constant speed is exactly
the offset :math:`\rho\,G'(0)` the transient settles at, i.e. a lag
:math:`\tau = -G'(0)/G(0)` (:func:`lazyveh_ctrl.lag_times`).

Where laziness ends
-------------------
The chapter's claims hold for its linear tire. :func:`laziness_limit` runs its
maneuvers on the nonlinear plant (:mod:`lazyveh_ctrl.nonlinear`, a saturating
tire law) at lateral accelerations up to close to the steady-state limit,
predicts them by the linear S-gains and by the nonlinear steady state, and
reports the level at which each prediction's error passes 5 % and 10 % of
the signal's peak: the *laziness limit* (:class:`LazinessLimit`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping, Sequence

import control as ct
import numpy as np
from scipy import optimize

from .core import kinematics
from .core.conventions import DT, OUTPUTS, SIGNAL_UNITS, finite_or_none
from .core.model import GRAVITY, lateral_acceleration, state_matrices
from .core.reprs import short_repr
from .errors import (
    CriticalSpeedError,
    LazyVehError,
    NoSteadyStateError,
    OperatingPointError,
    OptionError,
    VehicleParameterError,
    check_numbers,
    check_option,
    check_positive,
)
from .maneuvers import (
    A_X_MAX,
    CHAPTER_A_Y_MAX,
    Maneuver,
    chapter_speed_ramp,
    chapter_steer_ramp,
    check_time_grid,
    speed_ramp,
    steer_ramp,
    time_grid,
)
from .nonlinear import handling_diagram, nonlinear_steady_state, simulate_nonlinear
from .plant import below_critical, critical_speeds, steady_state_gains
from .simulation import is_saturating, simulate
from .tires import TIRE_MODELS, TIRE_RANGES, Tire
from .vehicle import Vehicle

__all__ = [
    "COMPARED_OUTPUTS",
    "LIMIT_KINDS",
    "LIMIT_LEVELS",
    "LIMIT_OUTPUTS",
    "LIMIT_THRESHOLDS",
    "LazinessCrossing",
    "LazinessLimit",
    "LazinessMap",
    "QSSComparison",
    "QSS_PREDICTIONS",
    "SignalComparison",
    "WORST",
    "compare_qss",
    "laziness_limit",
    "laziness_map",
    "qss_response",
]

#: Outputs compared between transient and QSS responses.
COMPARED_OUTPUTS = ("v_y", "r", "a_y", "beta", "kappa", "x_0", "y_0")
_LAG_BOUND = 2.0  # s, search interval of the least-squares lag


def _qss_gains(vehicle: Vehicle, v_x) -> np.ndarray:
    """:func:`steady_state_gains` where a steady state exists; nan at and above v_c (no QSS)."""
    v = np.asarray(v_x, dtype=float)
    steady = below_critical(v, critical_speeds(vehicle.params))
    if steady.all():
        return steady_state_gains(vehicle, v)
    out = np.full(v.shape + (len(OUTPUTS),), np.nan)
    out[steady] = steady_state_gains(vehicle, v[steady])
    return out


def _qss_signals(vehicle: Vehicle, v_x, delta) -> dict[str, np.ndarray]:
    s = _qss_gains(vehicle, v_x)
    out = {name: s[..., i] * delta for i, name in enumerate(("v_y", "r", "beta", "a_y",
                                                             "kappa"))}
    x_0, y_0 = kinematics.steady_state_icr(delta, s[..., 2], s[..., 4])  # (1.78)-(1.79)
    out["x_0"], out["y_0"] = x_0, y_0
    return out


def qss_response(vehicle: Vehicle, maneuver: Maneuver, *, timepts=None) -> ct.TimeResponseData:
    """Quasi-steady-state response: the steady state at the instantaneous inputs.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    maneuver : Maneuver
        Inputs v_x(t) [m/s], delta(t) [rad].
    timepts : array_like, optional
        Times [s]; default as in :func:`lazyveh_ctrl.simulate`.

    Returns
    -------
    control.TimeResponseData
        Outputs :data:`COMPARED_OUTPUTS`: ``v_y = S_y delta``, ``r = S_r
        delta``, ``a_y = S_a delta``, ``beta = S_beta delta``, ``kappa =
        S_kappa delta`` (eqs. 1.21-1.24, 1.40) and the ICR ``x_0, y_0`` of
        eqs. (1.78)-(1.79) (infinite where delta = 0); inputs ``v_x, delta``.
        At and above an oversteer car's critical speed there is no steady
        state (:func:`lazyveh_ctrl.plant.below_critical`): nan there.
    """
    t = time_grid([maneuver]) if timepts is None else check_time_grid(timepts)
    v_x, delta = maneuver.inputs(t)
    sig = _qss_signals(vehicle, v_x, delta)
    return ct.TimeResponseData(
        t, np.array([sig[k] for k in COMPARED_OUTPUTS]), None, np.vstack([v_x, delta]),
        issiso=False, output_labels=list(COMPARED_OUTPUTS), input_labels=["v_x", "delta"],
        title="quasi-steady state", sysname=f"{vehicle.name or 'vehicle'} QSS")


def _predicted_offsets(vehicle: Vehicle, t, v_x, delta) -> dict[str, np.ndarray]:
    """First-order adiabatic prediction of transient minus QSS for every signal."""
    s = _qss_gains(vehicle, v_x)
    xs = np.stack([s[:, 0] * delta, s[:, 1] * delta], axis=-1)       # (n, 2)
    xs_dot = np.gradient(xs, t, axis=0, edge_order=2)
    # Exact derivative where inputs are linear: use one-sided slopes per interval.
    a, _ = state_matrices(vehicle.params, v_x)
    e = np.linalg.solve(a, xs_dot[..., None])[..., 0]                 # A^-1 dx_ss/dt
    x = xs + e
    pred = {"v_y": x[:, 0], "r": x[:, 1], "beta": x[:, 0] / v_x,
            "a_y": lateral_acceleration(vehicle.params, v_x, x[:, 0], x[:, 1], delta),
            "kappa": x[:, 1] / v_x}
    pred["x_0"], pred["y_0"] = kinematics.body_icr(pred["beta"], pred["kappa"])
    qss = _qss_signals(vehicle, v_x, delta)
    with np.errstate(invalid="ignore"):
        return {k: pred[k] - qss[k] for k in COMPARED_OUTPUTS}


@dataclasses.dataclass(frozen=True)
class SignalComparison:
    """Transient against QSS for one signal.

    Attributes
    ----------
    name : str
        Signal name.
    error : ndarray
        Transient minus QSS at each time [signal unit].
    max_abs_error : float
        Largest ``|error|`` over finite samples.
    max_rel_error : float
        ``max_abs_error`` over the largest ``|QSS|`` of the signal.
    t_of_max : float
        Time of the largest error [s].
    lag_ls : float
        Least-squares time shift [s]: the ``tau`` in [-2, 2] s that best
        fits ``transient(t) ~ QSS(t - tau)``; positive means the transient
        lags.
    lag_analytic : float
        Lag predicted by the adiabatic correction during the ramps
        (``-offset / dQSS/dt``, median over the samples where the QSS slope
        exceeds half its peak) [s]; for a steer ramp at constant speed this
        is ``-G'(0)/G(0)``. Both lags are nan if the QSS signal changes by
        less than 0.1 % of its size (e.g. the tangent point x_0 in a steer
        ramp), where a time shift means nothing.
    predicted_offset : ndarray
        The adiabatic prediction of ``error``.
    """

    name: str
    error: np.ndarray
    max_abs_error: float
    max_rel_error: float
    t_of_max: float
    lag_ls: float
    lag_analytic: float
    predicted_offset: np.ndarray

    def __repr__(self) -> str:
        return short_repr(self, "name", "max_abs_error", "max_rel_error", "t_of_max",
                          "lag_ls", "lag_analytic", unit=SIGNAL_UNITS[self.name])

    @property
    def summary(self) -> dict:
        """The scalar fields, JSON-ready (nan becomes None)."""
        num = finite_or_none
        return {"max_abs_error": num(self.max_abs_error),
                "max_rel_error": num(self.max_rel_error), "t_of_max": num(self.t_of_max),
                "lag_ls": num(self.lag_ls), "lag_analytic": num(self.lag_analytic),
                "unit": SIGNAL_UNITS[self.name]}


@dataclasses.dataclass(frozen=True)
class QSSComparison(Mapping):
    """Result of :func:`compare_qss`: per-signal comparisons and the responses.

    A read-only mapping from a signal name to its :class:`SignalComparison`
    (``cmp["r"]``, ``list(cmp)``, ``cmp.items()``), in the order of
    :data:`COMPARED_OUTPUTS`.

    Attributes
    ----------
    vehicle : Vehicle
        The car.
    maneuver : Maneuver
        The maneuver.
    transient, qss : control.TimeResponseData
        The transient and the QSS response.
    signals : dict
        The comparisons, the mapping's items.
    """

    vehicle: Vehicle
    maneuver: Maneuver
    transient: ct.TimeResponseData
    qss: ct.TimeResponseData
    signals: dict[str, SignalComparison]

    def __getitem__(self, name: str) -> SignalComparison:
        return self.signals[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.signals)

    def __len__(self) -> int:
        return len(self.signals)

    def __repr__(self) -> str:
        return short_repr(self, "vehicle", "maneuver",
                          lag_analytic={k: c.lag_analytic for k, c in self.items()})

    @property
    def summary(self) -> dict:
        """Per-signal scalar results, JSON-ready."""
        return {k: v.summary for k, v in self.items()}

    def plot(self, ax=None, **kw):
        """Draw the QSS against the transient response.

        :func:`lazyveh_ctrl.plotting.plot_qss_comparison` on this result.

        Parameters
        ----------
        ax : matplotlib.axes.Axes or array of Axes, optional
            Axes to draw in; default a new figure.
        **kw
            Passed to :func:`~lazyveh_ctrl.plotting.plot_qss_comparison`
            (``outputs``: one name or several).

        Returns
        -------
        lazyveh_ctrl.plotting.base.PlotResult
            A ``ct.ControlPlot``.
        """
        from .plotting.transient import plot_qss_comparison  # matplotlib only when drawing

        return plot_qss_comparison(self, ax=ax, **kw)


def _changes(q) -> bool:
    """Whether a QSS signal changes by more than 0.1 % of its size."""
    fin = q[np.isfinite(q)]
    return fin.size >= 3 and np.ptp(fin) > 1e-3 * np.max(np.abs(fin))


def _ls_lag(t, y, q) -> float:
    good = np.isfinite(y) & np.isfinite(q)
    if good.sum() < 3 or not _changes(q[good]):
        return math.nan
    tg, yg, qg = t[good], y[good], q[good]

    def cost(tau):
        shifted = np.interp(tg - tau, tg, qg)
        return float(np.sum((yg - shifted) ** 2))

    res = optimize.minimize_scalar(cost, bounds=(-_LAG_BOUND, _LAG_BOUND), method="bounded",
                                   options={"xatol": 1e-7})
    return float(res.x)


def _analytic_lag(t, q, offset) -> float:
    if not _changes(q):
        return math.nan
    with np.errstate(invalid="ignore"):
        slope = np.gradient(q, t)
    ok = np.isfinite(slope) & np.isfinite(offset)
    if not ok.any() or np.max(np.abs(slope[ok])) == 0:
        return math.nan
    strong = ok & (np.abs(slope) >= 0.5 * np.max(np.abs(slope[ok])))
    return float(np.median(-offset[strong] / slope[strong]))


def _check_single_trace(response) -> None:
    """LazyVehError unless ``response`` is a time response of one maneuver (one trace)."""
    if not isinstance(response, ct.TimeResponseData):
        raise LazyVehError(f"response must be a control.TimeResponseData of one maneuver "
                           f"(from simulate), got {type(response).__name__}",
                           argument="response")
    if response.ntraces > 1 or np.ndim(response.outputs) > 2:
        raise LazyVehError(
            f"response must be a single trace (the response of one maneuver, "
            f"simulate(vehicle, maneuver)), got a batch of {response.ntraces} trace(s)",
            argument="response")


def compare_qss(vehicle: Vehicle, maneuver: Maneuver,
                response: ct.TimeResponseData | None = None, *,
                engine: str | None = None) -> QSSComparison:
    """Compare the transient response of a maneuver with its QSS response.

    Parameters
    ----------
    vehicle : Vehicle
        The car. If ``response`` is None it is simulated on its own plant
        (:func:`lazyveh_ctrl.simulate`: the nonlinear one for a saturating
        tire); the QSS is the chapter's, the linear S-gains.
    maneuver : Maneuver
        The maneuver.
    response : control.TimeResponseData, optional
        A transient response from :func:`lazyveh_ctrl.simulate` of this one
        maneuver (a single trace, not a batch); simulated with ``engine``
        if not given.
    engine : str, optional
        Engine used when ``response`` is None (default :func:`lazyveh_ctrl.simulate`'s
        for the car).

    Returns
    -------
    QSSComparison
        For each of ``v_y, r, a_y, beta, kappa, x_0, y_0``: the error series,
        max abs error (and relative to the signal's max), its time, the lag by
        least-squares time shift and the analytic lag. The ICR errors are
        ``nan`` where the QSS path curvature is below a tenth of its peak
        (the ICR goes to infinity in straight driving), and are measured on
        the rest. A signal the response does not carry (the ICR outputs of
        :func:`lazyveh_ctrl.nonlinear.simulate_nonlinear`) is left out.

    Raises
    ------
    LazyVehError
        If ``response`` is not a :class:`control.TimeResponseData` of one
        trace (a batch of maneuvers is compared one trace at a time).

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle, maneuvers
    >>> car = Vehicle.from_preset("chapter")
    >>> cmp = compare_qss(car, maneuvers.chapter_steer_ramp(car))
    >>> round(cmp["r"].lag_analytic, 4)
    0.0945
    """
    resp = simulate(vehicle, maneuver, engine=engine) if response is None else response
    _check_single_trace(resp)
    t = np.asarray(resp.time, dtype=float)
    qss = qss_response(vehicle, maneuver, timepts=t)
    v_x, delta = maneuver.inputs(t)
    offsets = _predicted_offsets(vehicle, t, v_x, delta)
    kappa_q = np.abs(qss.outputs[COMPARED_OUTPUTS.index("kappa")])
    icr_valid = kappa_q >= 0.1 * np.max(kappa_q) if np.max(kappa_q) > 0 else kappa_q > 0
    signals = {}
    for i, name in enumerate(COMPARED_OUTPUTS):
        if name not in resp.output_labels:  # a response without the ICR outputs
            continue
        y = np.asarray(resp.outputs[name], dtype=float)
        q = qss.outputs[i]
        with np.errstate(invalid="ignore"):
            err = y - q
        if name in ("x_0", "y_0"):
            # The ICR is at infinity in straight driving: compare it only where
            # the QSS turn is at least a tenth as tight as the tightest one.
            err = np.where(icr_valid, err, np.nan)
            y, q = np.where(icr_valid, y, np.nan), np.where(icr_valid, q, np.nan)
        finite = np.isfinite(err)
        if finite.any():
            k = int(np.argmax(np.where(finite, np.abs(err), -1.0)))
            peak = float(np.max(np.abs(q[np.isfinite(q)]))) if np.isfinite(q).any() else 0.0
            max_abs = float(abs(err[k]))
            rel = max_abs / peak if peak > 0 else math.nan
            t_max = float(t[k])
        else:
            max_abs = rel = t_max = math.nan
        signals[name] = SignalComparison(
            name=name, error=err, max_abs_error=max_abs, max_rel_error=rel, t_of_max=t_max,
            lag_ls=_ls_lag(t, y, q), lag_analytic=_analytic_lag(t, q, offsets[name]),
            predicted_offset=offsets[name])
    return QSSComparison(vehicle, maneuver, resp, qss, signals)


@dataclasses.dataclass(frozen=True)
class LazinessMap:
    """Max QSS deviation and deviation time over ramp magnitude x ramp rate.

    Attributes
    ----------
    kind : str
        ``'speed'`` (v_x ramps at constant steer) or ``'steer'``.
    magnitudes : ndarray
        Ramp magnitudes [m/s or rad].
    rates : ndarray
        Ramp rates [m/s^2 or rad/s].
    output : str
        The output measured.
    max_error : ndarray, shape (n_magnitudes, n_rates)
        Max ``|transient - QSS|`` [signal unit].
    deviation_time : ndarray, shape (n_magnitudes, n_rates)
        Time during which ``|transient - QSS|`` exceeds ``threshold`` [s].
    threshold : float
        Threshold of ``deviation_time`` [signal unit].
    """

    kind: str
    magnitudes: np.ndarray
    rates: np.ndarray
    output: str
    max_error: np.ndarray
    deviation_time: np.ndarray
    threshold: float

    def __repr__(self) -> str:
        return short_repr(self, "kind", "output", "magnitudes", "rates", "max_error",
                          "deviation_time", "threshold")

    @property
    def claims(self) -> dict[str, bool]:
        """The chapter's two claims (Figs. 1.19-1.22), checked on the map.

        ``'smaller_rate_lazier'``: at every magnitude the max error grows
        with the rate. ``'smaller_magnitude_shorter'``: at every rate the
        deviation time grows with the magnitude.
        """
        return {
            "smaller_rate_lazier": bool(np.all(np.diff(self.max_error, axis=1) > 0)),
            "smaller_magnitude_shorter": bool(np.all(np.diff(self.deviation_time, axis=0)
                                                     >= 0)),
        }

    def plot(self, ax=None, **kw):
        """Draw the two maps (:func:`lazyveh_ctrl.plotting.plot_laziness_map`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes or array of Axes, optional
            Axes to draw in; default a new figure.
        **kw
            Passed to :func:`~lazyveh_ctrl.plotting.plot_laziness_map`.

        Returns
        -------
        lazyveh_ctrl.plotting.base.PlotResult
            A ``ct.ControlPlot``.
        """
        from .plotting.transient import plot_laziness_map  # matplotlib only when drawing

        return plot_laziness_map(self, ax=ax, **kw)


def _ramp_values(name: str, values, unit: str) -> np.ndarray:
    """A non-empty 1-D sequence of finite numbers > 0 [unit].

    Numbers by :func:`~lazyveh_ctrl.errors.check_numbers`, each finite and > 0 by
    :func:`~lazyveh_ctrl.errors.check_positive`.
    """
    arr = check_numbers(name, values, unit)
    if arr.ndim != 1 or arr.size == 0:
        raise OperatingPointError(f"{name} must be a non-empty 1-D sequence of numbers > 0 "
                                  f"{unit}, got {values!r}", argument=name)
    return np.array([check_positive(name, v, unit) for v in arr])


def laziness_map(vehicle: Vehicle, kind: str = "steer", magnitudes: Sequence[float] | None = None,
                 rates: Sequence[float] | None = None, *, output: str = "a_y",
                 threshold: float | None = None, v_x: float = 20.0, v_x_start: float = 10.0,
                 delta: float = math.radians(2.0), delta_start: float = math.radians(1.0),
                 settle: float = 3.0, dt: float = 0.005) -> LazinessMap:
    """Laziness map: QSS deviation over a grid of ramp magnitude x ramp rate.

    Turns the qualitative claims of Figs. 1.19-1.22 into numbers. All ramps
    of the grid run as one batch through :func:`lazyveh_ctrl.simulate` (the
    fast engine for the linear tire).

    Parameters
    ----------
    vehicle : Vehicle
        The car. With a saturating ``vehicle.tire`` (Fiala, Pacejka) the ramps
        run on the nonlinear plant (:func:`lazyveh_ctrl.simulate` dispatches,
        :func:`lazyveh_ctrl.simulation.is_saturating`: one stacked
        ``solve_ivp`` batch) and the QSS stays the chapter's, the linear
        S-gains: the map then shows where the saturating car stops being
        lazy.
    kind : {'steer', 'speed'}
        Steer ramps at constant ``v_x`` from ``delta_start``, or speed ramps
        at constant ``delta`` from ``v_x_start``.
    magnitudes : sequence of float, optional
        Ramp sizes [rad or m/s], at least one, each finite and > 0; default
        0.25-1 deg (from 1 deg at 20 m/s) or 3.75-15 m/s (from 10 m/s at 2
        deg), which keep the chapter's car within a_y <= 0.5 g.
    rates : sequence of float, optional
        Ramp rates [rad/s or m/s^2], at least one, each finite and > 0;
        default 0.5-4 deg/s or 2-15 m/s^2.
    output : str
        The output measured, one of :data:`COMPARED_OUTPUTS`.
    threshold : float, optional
        Threshold for the deviation time [output unit]; default 1 % of the
        chapter's a_y,max (0.0491 m/s^2) for ``a_y``, else 1 % of the largest
        QSS change over the grid.
    v_x, v_x_start, delta, delta_start : float
        Operating point [m/s], [rad].
    settle : float
        Hold after each ramp [s].
    dt : float
        Time step of the output grid [s].

    Returns
    -------
    LazinessMap
        The maps and the threshold; :attr:`LazinessMap.claims` checks the
        chapter's claims.

    Raises
    ------
    OperatingPointError
        If ``magnitudes`` or ``rates`` is empty, not 1-D, or has a value
        that is not a finite number > 0, or ``threshold`` is not a finite
        number > 0 (the message names the argument, its unit and the value).
    """
    check_option("kind", kind, ("steer", "speed"))
    check_option("output", output, COMPARED_OUTPUTS)
    if threshold is not None:
        threshold = check_positive("threshold", threshold, SIGNAL_UNITS[output])
    if kind == "steer":
        mags = _ramp_values("magnitudes", np.radians([0.25, 0.5, 0.75, 1.0])
                            if magnitudes is None else magnitudes, "rad")
        rts = _ramp_values("rates", np.radians([0.5, 1.0, 2.0, 4.0])
                           if rates is None else rates, "rad/s")
        build = [[steer_ramp(vehicle, v_x, delta_start, delta_start + mg, mg / rt, settle)
                  for rt in rts] for mg in mags]
    else:
        mags = _ramp_values("magnitudes", np.array([3.75, 7.5, 11.25, 15.0])
                            if magnitudes is None else magnitudes, "m/s")
        rts = _ramp_values("rates", np.array([2.0, 4.0, A_X_MAX, 15.0])
                           if rates is None else rates, "m/s^2")
        build = [[speed_ramp(vehicle, v_x_start, v_x_start + mg, mg / rt, delta, settle)
                  for rt in rts] for mg in mags]
    flat = [m for row in build for m in row]
    t = time_grid(flat, dt)
    resp = simulate(vehicle, flat, timepts=t, outputs=[output])  # the car's own plant
    errors, changes = [], []
    for i, m in enumerate(flat):
        v, d = m.inputs(t)
        q = _qss_signals(vehicle, v, d)[output]
        y = resp.outputs[output][i]
        errors.append(np.abs(y - q))
        changes.append(float(np.ptp(q)))
    if threshold is None:
        threshold = 0.01 * CHAPTER_A_Y_MAX if output == "a_y" else 0.01 * max(changes)
    dts = np.diff(t)
    max_err = np.array([np.nanmax(e) for e in errors]).reshape(mags.size, rts.size)
    dev = np.array([float(np.sum(dts[(e[:-1] > threshold) | (e[1:] > threshold)]))
                    for e in errors]).reshape(mags.size, rts.size)
    return LazinessMap(kind, mags, rts, output, max_err, dev, float(threshold))


# -- where laziness ends: the laziness limit on a saturating tire ---------------------------

#: The two QSS predictions of :func:`laziness_limit`: ``'linear'``, the
#: chapter's linear S-gains times the steer (:func:`qss_response`), and
#: ``'nonlinear'``, the nonlinear steady state at each instant's speed and
#: steer (:func:`lazyveh_ctrl.nonlinear_steady_state`).
QSS_PREDICTIONS = ("linear", "nonlinear")
#: Outputs :func:`laziness_limit` can measure (its ``outputs=``).
LIMIT_OUTPUTS = ("v_y", "r", "beta", "a_y", "kappa")
#: Maneuver kinds of :func:`laziness_limit` (those of :func:`laziness_map`).
LIMIT_KINDS = ("steer", "speed")
#: Default a_y levels of :func:`laziness_limit`: 0.10, 0.15, ..., 0.95 of the limit.
LIMIT_LEVELS = tuple(round(0.1 + 0.05 * k, 2) for k in range(18))
#: Default thresholds of :func:`laziness_limit`: 5 % and 10 % of the signal's peak.
LIMIT_THRESHOLDS = (0.05, 0.10)
#: Name of the worst of the measured signals in :attr:`LazinessLimit.errors`.
WORST = "worst"
# One stacked DOP853 run of all levels: in a batch solve_ivp controls the RMS
# error over the traces, so a little tighter than one trace needs; the max
# relative errors then agree with single tight runs to ~1e-8.
_LIMIT_SOLVER = {"rtol": 1e-10, "atol": 1e-12, "max_step": 0.05}
_CROSSING_STATUS = ("crossed", "never", "from_start")


@dataclasses.dataclass(frozen=True)
class LazinessCrossing:
    """Where one prediction's error on one signal first reaches a threshold.

    Attributes
    ----------
    prediction : str
        ``'linear'`` or ``'nonlinear'`` (:data:`QSS_PREDICTIONS`).
    output : str
        An output of :data:`LIMIT_OUTPUTS`, or ``'worst'`` (the largest error
        of the measured outputs at each level).
    threshold : float
        Max error relative to the signal's peak [-], e.g. 0.05.
    status : str
        ``'crossed'``: the error reaches the threshold inside the sweep, at
        ``level``. ``'never'``: it stays below the threshold at every level
        swept (``level`` and ``a_y`` are inf: the limit is not reached up to
        the largest level). ``'from_start'``: it is at or above the
        threshold already at the lowest level (``level`` is that level, an
        upper bound of the crossing).
    level : float
        The crossing as a fraction of :attr:`LazinessLimit.a_y_limit` [-].
    a_y : float
        The crossing as a lateral acceleration, ``level * a_y_limit`` [m/s^2].
    """

    prediction: str
    output: str
    threshold: float
    status: str
    level: float
    a_y: float

    def __repr__(self) -> str:
        return short_repr(self, "prediction", "output", "threshold", "status", "level", "a_y")

    def to_dict(self) -> dict:
        """Plain numbers for JSON (inf becomes None; ``status`` says why)."""
        return {"prediction": self.prediction, "output": self.output,
                "threshold": self.threshold, "status": self.status,
                "level": finite_or_none(self.level), "a_y": finite_or_none(self.a_y)}


@dataclasses.dataclass(frozen=True)
class LazinessLimit:
    r"""The laziness limit of a vehicle (see :func:`laziness_limit`).

    Attributes
    ----------
    vehicle : Vehicle
        The car, with the tire law of the plant.
    kind : str
        ``'steer'`` or ``'speed'`` (:data:`LIMIT_KINDS`).
    a_y_limit : float
        The lateral acceleration the levels are fractions of [m/s^2]: the
        steady-state limit of the handling diagram, or :math:`\mu g` for the
        linear tire (which has none).
    limit_basis : str
        ``'steady state'`` or ``'mu g'`` (the linear tire).
    mu : float or None
        Friction coefficient [-] of the tire, or the one whose :math:`\mu g`
        scales the linear tire's levels.
    v_ref : float
        Speed at which a level's steady state is set [m/s]: 20 m/s (steer
        ramp), 25 m/s (the top of the speed ramp).
    levels : ndarray
        The a_y levels, fractions of ``a_y_limit`` [-].
    a_y : ndarray
        The levels as steady-state lateral accelerations at ``v_ref`` [m/s^2].
    delta : ndarray
        The steer that gives each level in steady state at ``v_ref`` [rad]
        (the final steer of the ramp, or the constant steer of the speed
        ramp).
    outputs : tuple of str
        The outputs measured.
    thresholds : tuple of float
        The thresholds [-].
    errors : dict
        ``errors[prediction][output]``: the max ``|transient - QSS|`` over
        the maneuver relative to the peak ``|transient|``, one per level
        [-]; ``output`` is one of ``outputs`` or ``'worst'``.
    crossings : tuple of LazinessCrossing
        One per prediction, output (and ``'worst'``) and threshold.
    """

    vehicle: Vehicle
    kind: str
    a_y_limit: float
    limit_basis: str
    mu: float | None
    v_ref: float
    levels: np.ndarray
    a_y: np.ndarray
    delta: np.ndarray
    outputs: tuple
    thresholds: tuple
    errors: dict
    crossings: tuple

    def __repr__(self) -> str:
        # the key numbers: where the worst signal's error passes each threshold [m/s^2]
        worst = {f"{p}_a_y": tuple(self.crossing(p, th).a_y for th in self.thresholds)
                 for p in QSS_PREDICTIONS}
        return short_repr(self, "vehicle", "kind", "a_y_limit", "limit_basis", "thresholds",
                          **worst)

    def crossing(self, prediction: str, threshold: float,
                 output: str = WORST) -> LazinessCrossing:
        """The crossing of one prediction, threshold and output (default the worst).

        Raises
        ------
        OptionError
            A prediction, threshold or output that was not measured.
        """
        check_option("prediction", prediction, QSS_PREDICTIONS)
        check_option("output", output, self.outputs + (WORST,))
        check_option("threshold", threshold, self.thresholds)
        return next(c for c in self.crossings if (c.prediction, c.output, c.threshold)
                    == (prediction, output, threshold))

    def to_dict(self) -> dict:
        """Plain numbers for JSON (SI units; inf becomes None)."""
        tire = self.vehicle.tire
        return {
            "vehicle": self.vehicle.name, "tire": tire.model, "mu": self.mu,
            "kind": self.kind, "a_y_limit": self.a_y_limit, "limit_basis": self.limit_basis,
            "v_ref": self.v_ref, "levels": self.levels.tolist(), "a_y": self.a_y.tolist(),
            "delta": self.delta.tolist(), "outputs": list(self.outputs),
            "thresholds": list(self.thresholds),
            "errors": {p: {s: e.tolist() for s, e in by.items()}
                       for p, by in self.errors.items()},
            "crossings": [c.to_dict() for c in self.crossings],
            "units": {"a_y_limit": "m/s^2", "v_ref": "m/s", "a_y": "m/s^2", "delta": "rad",
                      "levels": "-", "errors": "-", "thresholds": "-"},
        }

    def plot(self, ax=None, **kw):
        """Draw each prediction's error against the a_y level.

        :func:`lazyveh_ctrl.plotting.plot_laziness_limit` on this result.

        Parameters
        ----------
        ax : matplotlib.axes.Axes or array of Axes, optional
            Axes to draw in; default a new figure.
        **kw
            Passed to :func:`~lazyveh_ctrl.plotting.plot_laziness_limit` (``outputs``).

        Returns
        -------
        lazyveh_ctrl.plotting.base.PlotResult
            A ``ct.ControlPlot``.
        """
        from .plotting.handling import plot_laziness_limit  # matplotlib only when drawing

        return plot_laziness_limit(self, ax=ax, **kw)


def _limit_vehicle(vehicle: Vehicle, tire, mu) -> tuple[Vehicle, float | None]:
    """The car with the plant's tire, and the friction coefficient of the levels."""
    if not isinstance(vehicle, Vehicle):
        raise TypeError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    if mu is not None:
        low, high, _ = TIRE_RANGES["mu"]
        value = check_positive("mu", mu, "[-]", VehicleParameterError)
        if not low <= value <= high:
            raise VehicleParameterError(
                f"mu must be >= {low:g} and <= {high:g} [-] (ice to a racing slick), got "
                f"{value!r}")
        mu = value
    own = vehicle.tire
    if tire is None:
        base = own
    elif isinstance(tire, Tire):
        base = tire
    elif isinstance(tire, str) and tire in TIRE_MODELS:
        if tire == "linear":
            base = Tire(cg_height=own.cg_height)
        elif tire == own.model:
            base = own
        elif tire == "pacejka":
            raise VehicleParameterError(
                "tire 'pacejka' needs the Magic Formula shapes C and E of both axles: give "
                "a Tire('pacejka', mu=..., C_front=..., E_front=..., C_rear=..., E_rear=...) "
                "or a vehicle whose tire is one")
        else:
            if mu is None and own.mu is None:
                raise VehicleParameterError(
                    f"tire {tire!r} needs mu [-], the friction coefficient (>= 0.01 and <= 3)")
            base = Tire(tire, mu=mu if mu is not None else own.mu, cg_height=own.cg_height)
    else:
        raise OptionError(f"tire must be None (the vehicle's), a Tire or one of "
                          f"{', '.join(map(repr, TIRE_MODELS))}; got {tire!r}")
    if base.model == "linear":
        if mu is None:
            raise VehicleParameterError(
                "the linear tire has no a_y limit: give mu [-] (>= 0.01 and <= 3), and the "
                "levels are fractions of mu g")
        return vehicle.replace(tire=base), mu
    if mu is not None and mu != base.mu:
        base = dataclasses.replace(base, mu=mu)
    return vehicle.replace(tire=base), base.mu


def _check_levels(levels) -> np.ndarray:
    text = "levels must be a 1-D increasing sequence of at least 2 fractions of the a_y limit"
    arr = check_numbers("levels", levels, "[-]")  # strings and booleans are refused
    if arr.ndim != 1 or arr.size < 2:
        raise OperatingPointError(f"{text} [-], got {levels!r}", argument="levels")
    bad = ~((arr > 0) & (arr < 1))
    if np.any(bad):
        raise OperatingPointError(
            f"{text}, each > 0 and < 1 [-] (at 1 and beyond there is no steady state), got "
            f"{float(arr[bad][0])!r}", argument="levels")
    if np.any(np.diff(arr) <= 0):
        raise OperatingPointError(f"{text}, strictly increasing [-], got {arr.tolist()}",
                                  argument="levels")
    return arr


def _check_thresholds(thresholds) -> tuple:
    text = "thresholds must be increasing relative errors, each > 0 and < 10 [-]"
    arr = np.atleast_1d(check_numbers("thresholds", thresholds, "[-]"))
    if (arr.ndim != 1 or arr.size == 0
            or not np.all((arr > 0) & (arr < 10)) or np.any(np.diff(arr) <= 0)):
        raise OperatingPointError(f"{text}, got {thresholds!r}", argument="thresholds")
    return tuple(float(x) for x in arr)


def _check_outputs(outputs) -> tuple:
    names = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    if not names:
        raise OptionError(f"outputs must name at least one of {', '.join(LIMIT_OUTPUTS)}")
    for name in names:
        check_option("outputs", name, LIMIT_OUTPUTS)
    if len(set(names)) != len(names):
        raise OptionError(f"outputs must not repeat a name, got {list(names)}")
    return names


def _crossing(levels, errors, threshold) -> tuple[str, float]:
    """Status and level where ``errors`` first reaches ``threshold`` (linear interpolation)."""
    above = np.nonzero(errors >= threshold)[0]
    if above.size == 0:
        return "never", math.inf
    k = int(above[0])
    if k == 0:
        return "from_start", float(levels[0])
    e0, e1 = errors[k - 1], errors[k]
    return "crossed", float(levels[k - 1] + (threshold - e0) / (e1 - e0)
                            * (levels[k] - levels[k - 1]))


def _template(car: Vehicle, kind: str) -> tuple[Maneuver, float]:
    """The chapter's maneuver of ``kind`` (its timing) and the speed its level is set at."""
    if kind == "steer":
        return chapter_steer_ramp(car), 20.0
    return chapter_speed_ramp(car), 25.0


def _nonlinear_qss(car: Vehicle, t, v_x, delta, a_x, names, levels, a_y):
    """Nonlinear steady state at every (v_x, delta) of the batch, per signal (level, time)."""
    out = {n: np.empty(delta.shape) for n in names}
    for a in np.unique(a_x):
        cols = np.nonzero(a_x == a)[0]
        try:
            ss = nonlinear_steady_state(car, v_x[cols], delta[:, cols], a_x=float(a))
        except (NoSteadyStateError, CriticalSpeedError) as exc:
            for i, level in enumerate(levels):   # name the first level that has none
                try:
                    nonlinear_steady_state(car, v_x[cols], delta[i, cols], a_x=float(a))
                except (NoSteadyStateError, CriticalSpeedError):
                    raise NoSteadyStateError(
                        f"level {level:.6g} (a_y = {a_y[i]:.6g} m/s^2): the maneuver has no "
                        f"steady state at some instant (a_x = {a:.6g} m/s^2): {exc}") from None
            raise
        for n in names:
            out[n][:, cols] = getattr(ss, n)
    return out


def laziness_limit(vehicle: Vehicle, *, tire: Tire | str | None = None,
                   mu: float | None = None, kind: str = "steer", levels=None,
                   thresholds=LIMIT_THRESHOLDS, outputs=("r", "v_y", "a_y"),
                   dt: float = DT) -> LazinessLimit:
    r"""The laziness limit: the a_y level at which QSS predictions stop being good.

    The chapter's maneuver of ``kind`` is scaled to lateral accelerations
    from a small fraction of the car's steady-state limit up to close to it
    and run on the nonlinear plant (:func:`lazyveh_ctrl.simulate_nonlinear`,
    with the tire law); each run is predicted by quasi-steady states in two
    ways, and each prediction's max error is measured relative to the
    signal's peak. The laziness limit is the level at which that error
    first passes each threshold (5 % and 10 % by default).

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    tire : Tire or {'linear', 'fiala', 'pacejka'}, optional
        The plant's tire law; default the vehicle's. A name keeps the
        vehicle's CG height (and, for its own law, its numbers); ``'fiala'``
        needs ``mu``, ``'pacejka'`` a vehicle or ``Tire`` with the Magic
        Formula shapes.
    mu : float, optional
        Friction coefficient [-], 0.01 to 3: replaces the tire's. The linear
        tire has no limit and needs it: its levels are fractions of
        :math:`\mu g`.
    kind : {'steer', 'speed'}
        ``'steer'``: maneuver 2 of Sect. 1.3.1 (a steer ramp from 0 at
        20 m/s in the chapter's time :math:`t_1` of eq. (1.75), held 5 s);
        ``'speed'``: maneuver 1 (10 -> 25 -> 10 m/s at 7.5 m/s^2 at a
        constant steer). Their timing is kept and the steer scaled: a level
        is the steady-state :math:`a_y` at 20 m/s after the ramp, or at the
        top speed 25 m/s, as in eqs. (1.71) and (1.74).
    levels : sequence of float, optional
        Increasing a_y levels, fractions of the limit, each in (0, 1);
        default :data:`LIMIT_LEVELS` (0.1 to 0.95 in steps of 0.05).
    thresholds : sequence of float
        Increasing relative errors [-]; default (0.05, 0.10).
    outputs : sequence of str
        Outputs measured, of :data:`LIMIT_OUTPUTS`; default ``r, v_y, a_y``.
    dt : float
        Time step of the output grid [s] on which the errors are taken.

    Returns
    -------
    LazinessLimit
        The errors of both predictions per level and signal, and the
        crossings (:meth:`LazinessLimit.crossing`).

    Raises
    ------
    NoSteadyStateError
        A level (or an instant of its maneuver) without a steady state:
        beyond the fold of an oversteering car, where the steady state
        turns unstable before the limit, or a speed ramp that passes the
        critical speed. The message names the level and the largest one
        with a steady state. No level is left out silently.
    VehicleParameterError
        A bad ``mu`` (or none for the linear tire), or a tire law without
        its numbers.
    OperatingPointError
        Bad ``levels``, ``thresholds`` or ``dt``.
    OptionError
        An unknown ``kind``, ``tire`` or signal.

    Notes
    -----
    The predictions, for the signals :math:`y \in \{v_y, r, \beta, a_y,
    \kappa\}` at the instantaneous :math:`(v_x(t), \delta(t))`:

    .. math::

        y_{lin}(t) = S_y(v_x(t))\,\delta(t)
        \quad\text{(eqs. 1.21-1.24, 1.40)},\qquad
        y_{nl}(t) = y_{ss}(v_x(t), \delta(t)),

    the linear S-gains (the chapter's QSS, :func:`qss_response`) and the
    steady turn of the tire law (:func:`lazyveh_ctrl.nonlinear_steady_state`,
    which solves :math:`l a_y/v_x^2 + |\alpha_1|(a_y) - |\alpha_2|(a_y) =
    \delta`). Their error at a level is

    .. math::

        e = \frac{\max_t |y(t) - y_{pred}(t)|}{\max_t |y(t)|},

    with :math:`y` the nonlinear plant's response (the same denominator for
    both predictions). :math:`e_{lin}` holds the tire's nonlinearity and the
    transient lag; :math:`e_{nl}` the lag alone, which grows near the limit
    as the tires' local slopes fall. On the linear tire both are the same
    and do not depend on the level: the plant and both predictions are
    linear in the steer scale.

    The crossing of a threshold :math:`e^*` is found on the sweep: the first
    level :math:`\ell_k` with :math:`e(\ell_k) \ge e^*`, linearly
    interpolated between :math:`(\ell_{k-1}, e_{k-1})` and
    :math:`(\ell_k, e_k)`:
    :math:`\ell^* = \ell_{k-1} + (e^* - e_{k-1})(\ell_k - \ell_{k-1})/(e_k -
    e_{k-1})`. So a smaller threshold never crosses later. ``'never'`` and
    ``'from_start'`` (:class:`LazinessCrossing`) say the crossing lies
    beyond the sweep.

    All levels run as one stacked :func:`scipy.integrate.solve_ivp` system
    (DOP853, ``rtol=1e-10``) and the nonlinear steady states are solved
    vectorised over every sample, so the chapter car takes well under a
    second per kind.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle
    >>> from lazyveh_ctrl.laziness import laziness_limit
    >>> car = Vehicle.from_preset("chapter")
    >>> lim = laziness_limit(car, tire="fiala", mu=0.9, levels=[0.2, 0.5, 0.8])
    >>> round(lim.a_y_limit, 3), lim.limit_basis
    (8.829, 'steady state')
    >>> c = lim.crossing("linear", 0.10, "r")
    >>> c.status, 0.2 < c.level < 0.8
    ('crossed', True)
    """
    check_option("kind", kind, LIMIT_KINDS)
    names = _check_outputs(outputs)
    ths = _check_thresholds(thresholds)
    fractions = _check_levels(LIMIT_LEVELS if levels is None else levels)
    step = check_positive("dt", dt, "s", OperatingPointError)
    car, friction = _limit_vehicle(vehicle, tire, mu)
    template, v_ref = _template(car, kind)
    if not is_saturating(car):
        a_lim, basis = friction * GRAVITY, "mu g"
    else:
        diagram = handling_diagram(car, v_ref, n=2)
        a_lim, basis = float(diagram.a_y_limit), "steady state"
        reach = diagram.a_y_at_delta_max / a_lim
        if fractions[-1] * a_lim > diagram.a_y_at_delta_max:
            bad = float(fractions[fractions * a_lim > diagram.a_y_at_delta_max][0])
            raise NoSteadyStateError(
                f"level {bad:.6g} (a_y = {bad * a_lim:.6g} m/s^2) has no stable steady state "
                f"at v_x = {v_ref:g} m/s: the {car.name or 'vehicle'}'s steady state turns "
                f"unstable at a_y = {diagram.a_y_at_delta_max:.6g} m/s^2, level "
                f"{reach:.6g} of the limit {a_lim:.6g} m/s^2; give levels below {reach:.6g}")
    a_y = fractions * a_lim
    delta_ref = np.asarray(nonlinear_steady_state(car, v_ref, a_y=a_y).delta)
    unit = template.delta / template.delta[-1]
    mans = [Maneuver(template.time, template.v_x, unit * d, name=f"{template.name} at level "
                     f"{f:.3g}") for f, d in zip(fractions, delta_ref, strict=True)]
    t = time_grid([template], step)
    v_x = np.interp(t, template.time, template.v_x)
    delta = delta_ref[:, None] * np.interp(t, template.time, unit)[None, :]
    a_x = template.acceleration(t) if car.tire.load_transfer else np.zeros_like(t)
    predictions = {"nonlinear": _nonlinear_qss(car, t, v_x, delta, a_x, names, fractions, a_y)}
    gains = steady_state_gains(car, v_x)                                  # (time, 5)
    predictions["linear"] = {n: gains[:, OUTPUTS.index(n)] * delta for n in names}
    resp = simulate_nonlinear(car, mans, timepts=t, outputs=list(names),
                              solve_ivp_kwargs=_LIMIT_SOLVER)
    errors = {}
    for p in QSS_PREDICTIONS:
        errors[p] = {}
        for n in names:
            y = resp.outputs[n]
            errors[p][n] = (np.max(np.abs(y - predictions[p][n]), axis=1)
                            / np.max(np.abs(y), axis=1))
        errors[p][WORST] = np.max([errors[p][n] for n in names], axis=0)
    crossings = []
    for p in QSS_PREDICTIONS:
        for n in names + (WORST,):
            for th in ths:
                status, level = _crossing(fractions, errors[p][n], th)
                crossings.append(LazinessCrossing(p, n, th, status, level, level * a_lim))
    return LazinessLimit(
        vehicle=car, kind=kind, a_y_limit=float(a_lim), limit_basis=basis, mu=friction,
        v_ref=v_ref, levels=fractions, a_y=a_y, delta=delta_ref, outputs=names,
        thresholds=ths, errors=errors, crossings=tuple(crossings))
