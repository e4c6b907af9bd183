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
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import control as ct
import numpy as np
from scipy import optimize

from .core import kinematics
from .core.conventions import SIGNAL_UNITS, finite_or_none
from .core.model import lateral_acceleration, state_matrices
from .errors import check_option
from .maneuvers import (
    A_X_MAX,
    CHAPTER_A_Y_MAX,
    Maneuver,
    check_time_grid,
    speed_ramp,
    steer_ramp,
    time_grid,
)
from .plant import steady_state_gains
from .simulation import simulate
from .vehicle import Vehicle

__all__ = [
    "COMPARED_SIGNALS",
    "LazinessMap",
    "QSSComparison",
    "SignalComparison",
    "compare_qss",
    "laziness_map",
    "qss_response",
]

#: Signals compared between transient and QSS responses.
COMPARED_SIGNALS = ("v_y", "r", "a_y", "beta", "kappa", "x_0", "y_0")
_LAG_BOUND = 2.0  # s, search interval of the least-squares lag


def _qss_signals(vehicle: Vehicle, v_x, delta) -> dict[str, np.ndarray]:
    s = steady_state_gains(vehicle, v_x)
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
        Outputs :data:`COMPARED_SIGNALS`: ``v_y = S_y delta``, ``r = S_r
        delta``, ``a_y = S_a delta``, ``beta = S_beta delta``, ``kappa =
        S_kappa delta`` (eqs. 1.21-1.24, 1.40) and the ICR ``x_0, y_0`` of
        eqs. (1.78)-(1.79) (infinite where delta = 0); inputs ``v_x, delta``.
    """
    t = time_grid([maneuver]) if timepts is None else check_time_grid(timepts)
    v_x, delta = maneuver.inputs(t)
    sig = _qss_signals(vehicle, v_x, delta)
    return ct.TimeResponseData(
        t, np.array([sig[k] for k in COMPARED_SIGNALS]), None, np.vstack([v_x, delta]),
        issiso=False, output_labels=list(COMPARED_SIGNALS), input_labels=["v_x", "delta"],
        title="quasi-steady state", sysname=f"{vehicle.name or 'vehicle'} QSS")


def _predicted_offsets(vehicle: Vehicle, t, v_x, delta) -> dict[str, np.ndarray]:
    """First-order adiabatic prediction of transient minus QSS for every signal."""
    s = steady_state_gains(vehicle, v_x)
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
        return {k: pred[k] - qss[k] for k in COMPARED_SIGNALS}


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

    def summary(self) -> dict:
        """The scalar fields, JSON-ready (nan becomes None)."""
        num = finite_or_none
        return {"max_abs_error": num(self.max_abs_error),
                "max_rel_error": num(self.max_rel_error), "t_of_max": num(self.t_of_max),
                "lag_ls": num(self.lag_ls), "lag_analytic": num(self.lag_analytic),
                "unit": SIGNAL_UNITS[self.name]}


@dataclasses.dataclass(frozen=True)
class QSSComparison:
    """Result of :func:`compare_qss`: per-signal comparisons and the responses."""

    vehicle: Vehicle
    maneuver: Maneuver
    transient: ct.TimeResponseData
    qss: ct.TimeResponseData
    signals: dict[str, SignalComparison]

    def __getitem__(self, name: str) -> SignalComparison:
        return self.signals[name]

    def summary(self) -> dict:
        """Per-signal scalar results, JSON-ready."""
        return {k: v.summary() for k, v in self.signals.items()}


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


def compare_qss(vehicle: Vehicle, maneuver: Maneuver,
                response: ct.TimeResponseData | None = None, *,
                engine: str = "fast") -> QSSComparison:
    """Compare the transient response of a maneuver with its QSS response.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    maneuver : Maneuver
        The maneuver.
    response : control.TimeResponseData, optional
        A transient response from :func:`lazyveh_ctrl.simulate` (single
        trace); simulated with ``engine`` if not given.
    engine : str
        Engine used when ``response`` is None.

    Returns
    -------
    QSSComparison
        For each of ``v_y, r, a_y, beta, kappa, x_0, y_0``: the error series,
        max abs error (and relative to the signal's max), its time, the lag by
        least-squares time shift and the analytic lag. The ICR errors are
        ``nan`` where the QSS path curvature is below a tenth of its peak
        (the ICR goes to infinity in straight driving), and are measured on
        the rest.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle, maneuvers
    >>> car = Vehicle.from_preset("chapter")
    >>> cmp = compare_qss(car, maneuvers.chapter_steer_ramp(car))
    >>> round(cmp["r"].lag_analytic, 4)
    0.0945
    """
    resp = simulate(vehicle, maneuver, engine=engine) if response is None else response
    t = np.asarray(resp.time, dtype=float)
    qss = qss_response(vehicle, maneuver, timepts=t)
    v_x, delta = maneuver.inputs(t)
    offsets = _predicted_offsets(vehicle, t, v_x, delta)
    kappa_q = np.abs(qss.outputs[COMPARED_SIGNALS.index("kappa")])
    icr_valid = kappa_q >= 0.1 * np.max(kappa_q) if np.max(kappa_q) > 0 else kappa_q > 0
    signals = {}
    for i, name in enumerate(COMPARED_SIGNALS):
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
    signal : str
        The signal measured.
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
    signal: str
    max_error: np.ndarray
    deviation_time: np.ndarray
    threshold: float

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


def laziness_map(vehicle: Vehicle, kind: str = "steer", magnitudes: Sequence[float] | None = None,
                 rates: Sequence[float] | None = None, *, signal: str = "a_y",
                 threshold: float | None = None, v_x: float = 20.0, v_start: float = 10.0,
                 delta: float = math.radians(2.0), delta_start: float = math.radians(1.0),
                 settle: float = 3.0, dt: float = 0.005) -> LazinessMap:
    """Laziness map: QSS deviation over a grid of ramp magnitude x ramp rate.

    Turns the qualitative claims of Figs. 1.19-1.22 into numbers. All ramps
    of the grid run as one batch through the fast engine.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    kind : {'steer', 'speed'}
        Steer ramps at constant ``v_x`` from ``delta_start``, or speed ramps
        at constant ``delta`` from ``v_start``.
    magnitudes : sequence of float, optional
        Ramp sizes [rad or m/s]; default 0.25-1 deg (from 1 deg at 20 m/s) or
        3.75-15 m/s (from 10 m/s at 2 deg), which keep the chapter's car
        within a_y <= 0.5 g.
    rates : sequence of float, optional
        Ramp rates [rad/s or m/s^2]; default 0.5-4 deg/s or 2-15 m/s^2.
    signal : str
        One of :data:`COMPARED_SIGNALS`.
    threshold : float, optional
        Threshold for the deviation time [signal unit]; default 1 % of the
        chapter's a_y,max (0.0491 m/s^2) for ``a_y``, else 1 % of the largest
        QSS change over the grid.
    v_x, v_start, delta, delta_start : float
        Operating point [m/s], [rad].
    settle : float
        Hold after each ramp [s].
    dt : float
        Time step of the output grid [s].

    Returns
    -------
    LazinessMap
        The maps and the threshold; :meth:`LazinessMap.claims` checks the
        chapter's claims.
    """
    check_option("kind", kind, ("steer", "speed"))
    check_option("signal", signal, COMPARED_SIGNALS)
    if kind == "steer":
        mags = np.radians([0.25, 0.5, 0.75, 1.0]) if magnitudes is None else magnitudes
        rts = np.radians([0.5, 1.0, 2.0, 4.0]) if rates is None else rates
        build = [[steer_ramp(vehicle, v_x, delta_start, delta_start + mg, mg / rt, settle)
                  for rt in rts] for mg in mags]
    else:
        mags = np.array([3.75, 7.5, 11.25, 15.0]) if magnitudes is None else magnitudes
        rts = np.array([2.0, 4.0, A_X_MAX, 15.0]) if rates is None else rates
        build = [[speed_ramp(vehicle, v_start, v_start + mg, mg / rt, delta, settle)
                  for rt in rts] for mg in mags]
    mags, rts = np.asarray(mags, dtype=float), np.asarray(rts, dtype=float)
    flat = [m for row in build for m in row]
    t = time_grid(flat, dt)
    resp = simulate(vehicle, flat, timepts=t)
    errors, changes = [], []
    for i, m in enumerate(flat):
        v, d = m.inputs(t)
        q = _qss_signals(vehicle, v, d)[signal]
        y = resp.outputs[signal][i]
        errors.append(np.abs(y - q))
        changes.append(float(np.ptp(q)))
    if threshold is None:
        threshold = 0.01 * CHAPTER_A_Y_MAX if signal == "a_y" else 0.01 * max(changes)
    dts = np.diff(t)
    max_err = np.array([np.nanmax(e) for e in errors]).reshape(mags.size, rts.size)
    dev = np.array([float(np.sum(dts[(e[:-1] > threshold) | (e[1:] > threshold)]))
                    for e in errors]).reshape(mags.size, rts.size)
    return LazinessMap(kind, mags, rts, signal, max_err, dev, float(threshold))
