r"""The virtual proving ground: the industry's standard handling tests, run on the model.

The chapter measures how lazy a car is with its own lag
:math:`\tau = -G'(0)/G(0)` and the QSS errors; a vehicle-dynamics engineer
asks for the standard tests instead. Each function here runs one of them on
the vehicle's plant (the linear tire's eq. (1.14), or the saturating plant of
:mod:`lazyveh_ctrl.nonlinear` for a Fiala or Pacejka tire) through the
package's engines (:func:`lazyveh_ctrl.simulate`), and returns a
:class:`ProvingGroundResult`: its metrics (named, with units), its time
series (``control.TimeResponseData``), the curves to draw (``.plot()``) and a
verdict where the standard has one.

* :func:`step_steer`: ISO 7401 step steer (response times, overshoots, gains,
  the TB factor, with the chapter's :math:`\tau` beside them);
* :func:`frequency_response`: ISO 7401 continuous sinusoidal input, the
  closed form of ``ct.frequency_response`` and a simulated sine sweep;
* :func:`steady_state_circle`: ISO 4138 steady-state circular driving at
  constant radius;
* :func:`obstacle_avoidance`: ISO 3888-2 severe double lane change, the
  footprint through the cone gates on the car's best line
  (:func:`iso3888_2_best_road`; needs the vehicle's width and overhangs);
* :func:`sine_with_dwell`: FMVSS 126 (49 CFR 571.126) slowly increasing steer
  and sine with dwell, with its verdicts.

Each function's docstring states the clause it follows and the values it
assumes; where the standard leaves a choice (speed, a_y, amplitude) it is an
argument with the standard's default. The steer is the road-wheel steer
:math:`\delta` of the model: the standards' steering-wheel angles are the
vehicle's ``steering_ratio`` (an optional key of its TOML file, or the
tests' ``steering_ratio`` argument, which overrides it) times it, which
leaves every ratio and time of these tests unchanged; ISO 4138 adds its
steering-wheel gradient in deg/g when a ratio is known.

A test that cannot be run on the car (no steady state: above the critical
speed, beyond the tire limit) returns a failed result with its reason, not
an exception; bad arguments raise
:class:`~lazyveh_ctrl.errors.OperatingPointError` naming the argument.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from .core.conventions import (
    DELTA_RATE_MAX,
    DT,
    FMVSS126_A_FROM,
    ISO3888_2_PATHS,
    PROVING_GROUND_TESTS,
    finite_or_none,
)
from .core.model import GRAVITY, LINEAR_TIRE_A_Y, state_matrices
from .errors import (
    CriticalSpeedError,
    DivergenceError,
    NoSteadyStateError,
    OperatingPointError,
    check_option,
    check_positive,
)
from .maneuvers import Maneuver, time_grid
from .nonlinear import handling_diagram, nonlinear_steady_state
from .plant import below_critical, check_speed, critical_speeds, lag_times
from .simulation import simulate
from .vehicle import DIMENSION_RANGES, Vehicle

if TYPE_CHECKING:
    import control as ct

__all__ = [
    "FMVSS126_LIMITS",
    "A_FROM",
    "BEST_LINE_MARGIN",
    "ISO3888_2_PATHS",
    "ISO3888_2_SECTIONS",
    "NEEDS",
    "DEFAULT_STEERING_RATIO",
    "ISO7401_SPEED",
    "TESTS",
    "Curve",
    "Metric",
    "ProvingGroundResult",
    "Verdict",
    "frequency_response",
    "iso3888_2_best_road",
    "iso3888_2_gates",
    "iso3888_2_road",
    "missing",
    "obstacle_avoidance",
    "run_test",
    "sine_with_dwell",
    "steady_state_circle",
    "step_steer",
]

#: Test speed of ISO 7401 and FMVSS 126 [m/s]: 80 km/h.
ISO7401_SPEED = 80.0 / 3.6
#: Time from the start of the steer ramp to its 50 % point is half the ramp; a
#: linear ramp rises from 10 % to 90 % of its height in 0.8 of its duration.
_RAMP_10_90 = 0.8
#: The limits of FMVSS 126 (49 CFR 571.126; the sources read are in :func:`sine_with_dwell`):
#: S5.2.1 yaw rate 1.0 s after the completion of steer (COS) <= 35 % of the first peak;
#: S5.2.2 at 1.75 s <= 20 %; S5.2.3 lateral displacement 1.07 s after the beginning of
#: steer (BOS) >= 1.83 m (GVWR 3500 kg or less; 1.52 m above), for amplitudes of 5A or more.
FMVSS126_LIMITS = {"yaw_ratio_1s": 0.35, "yaw_ratio_1_75s": 0.20,
                   "lateral_displacement": 1.83, "lateral_displacement_heavy": 1.52,
                   "heavy_mass": 3500.0}
#: The steering ratio FMVSS 126 reads its hand-wheel numbers through when neither the
#: vehicle nor the call gives one [-] (a passenger car's 12 to 20).
DEFAULT_STEERING_RATIO = 16.0


@dataclasses.dataclass(frozen=True)
class Metric:
    """One number of a test: its value, SI unit and meaning.

    Attributes
    ----------
    name : str
    value : float
        nan where the quantity does not exist (no peak, no sign change).
    unit : str
        SI unit (``'1'`` for a ratio).
    description : str
        What it is, with the clause it follows.
    """

    name: str
    value: float
    unit: str
    description: str


@dataclasses.dataclass(frozen=True)
class Verdict:
    """One criterion of a standard: data, rendered by whoever prints it.

    Attributes
    ----------
    quantity : str
        The metric it judges.
    value : float
        Its value, in ``unit``.
    limit : float
        The limit, in ``unit``.
    unit : str
    kind : str
        ``'max'`` (value must be at most the limit) or ``'min'`` (at least).
    passed : bool
    clause : str
        The clause of the standard.
    where : str
        Which run (an amplitude) or time, empty if the test has one.
    """

    quantity: str
    value: float
    limit: float
    unit: str
    kind: str
    passed: bool
    clause: str
    where: str = ""


@dataclasses.dataclass(frozen=True, eq=False)
class Curve:
    """One line of a result's figure: ``y`` against ``x`` in panel ``panel``."""

    panel: str
    label: str
    x: np.ndarray
    y: np.ndarray
    x_label: str
    y_label: str
    style: str = "-"

    def __repr__(self) -> str:
        return f"<Curve {self.panel}: {self.label!r}, {np.size(self.x)} points>"


@dataclasses.dataclass(frozen=True, eq=False)
class ProvingGroundResult:
    """What a proving-ground test returns.

    Attributes
    ----------
    test : str
        The test's name, one of :data:`TESTS`.
    standard : str
        The standard and clause it follows.
    vehicle : Vehicle
    conditions : dict
        The values the test assumed (speed, a_y, amplitude ...), SI.
    metrics : dict of str to Metric
    verdicts : tuple of Verdict
        The standard's criteria (empty where it has none, as ISO 7401 and
        ISO 4138, which measure and do not judge).
    completed : bool
        Whether the test could be run; if not, ``reason`` says why (no
        steady state, above the critical speed) and the test counts as failed.
    reason : str
    response : control.TimeResponseData or None
        The simulated run (the first one, for a test of several runs).
    curves : tuple of Curve
        What :meth:`plot` draws.
    notes : tuple of str
        What the numbers alone do not say (why a run ended).
    """

    test: str
    standard: str
    vehicle: Vehicle
    conditions: dict
    metrics: dict
    verdicts: tuple = ()
    completed: bool = True
    reason: str = ""
    response: ct.TimeResponseData | None = None
    curves: tuple = ()
    notes: tuple = ()

    @property
    def passed(self) -> bool | None:
        """False if not completed or a criterion fails; True if all pass; None without one."""
        if not self.completed:
            return False
        if not self.verdicts:
            return None
        return all(v.passed for v in self.verdicts)

    def __getitem__(self, name: str) -> float:
        """The value of metric ``name``."""
        return self.metrics[name].value

    def to_dict(self) -> dict:
        """Plain numbers for JSON (SI; inf and nan become None), with the units."""
        return {
            "test": self.test, "standard": self.standard, "vehicle": self.vehicle.name,
            "tire": self.vehicle.tire.model, "completed": self.completed,
            "reason": self.reason, "passed": self.passed, "notes": list(self.notes),
            "conditions": {k: finite_or_none(v) if not isinstance(v, str) else v
                           for k, v in self.conditions.items()},
            "metrics": {m.name: finite_or_none(m.value) for m in self.metrics.values()},
            "units": {m.name: m.unit for m in self.metrics.values()},
            "verdicts": [dict(dataclasses.asdict(v), value=finite_or_none(v.value),
                              limit=finite_or_none(v.limit)) for v in self.verdicts],
        }

    def __repr__(self) -> str:
        state = ("not completed" if not self.completed else
                 {None: "no verdict", True: "passed", False: "failed"}[self.passed])
        return f"<ProvingGroundResult {self.test} of {self.vehicle.name!r}: {state}>"

    def plot(self, ax=None, **kw):
        """Draw the test's curves (:func:`lazyveh_ctrl.plotting.plot_proving_ground`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes or array of Axes, optional
            One per panel; default a new figure.
        **kw
            Passed to the plot function.

        Returns
        -------
        lazyveh_ctrl.plotting.base.PlotResult
        """
        from .plotting.proving_ground import plot_proving_ground  # matplotlib when drawing

        return plot_proving_ground(self, ax=ax, **kw)


# -- shared pieces --------------------------------------------------------------------------
def _check_range(name: str, value, unit: str, high: float) -> float:
    """A finite number in (0, high] as a float, or OperatingPointError naming it."""
    v = check_positive(name, value, unit)
    if v > high:
        raise OperatingPointError(f"{name} must be finite, > 0 {unit} and at most {high:g} "
                                  f"{unit}, got {v!r}", argument=name)
    return v


def _steering_ratio(vehicle: Vehicle, steering_ratio) -> float | None:
    """The ratio a test reads steering-wheel angles through: the argument, else the vehicle's.

    ``None`` when neither gives one; a given argument is checked as the vehicle's key is
    (:data:`lazyveh_ctrl.vehicle.DIMENSION_RANGES`), as an OperatingPointError naming it.
    """
    if steering_ratio is None:
        return vehicle.steering_ratio
    low, high = DIMENSION_RANGES["steering_ratio"]
    v = check_positive("steering_ratio", steering_ratio, "1")
    if not low <= v <= high:
        raise OperatingPointError(f"steering_ratio must be finite and between {low:g} and "
                                  f"{high:g} (hand wheel to road wheel), got {v!r}",
                                  argument="steering_ratio")
    return v


def _not_completed(test, standard, vehicle, conditions, reason) -> ProvingGroundResult:
    return ProvingGroundResult(test=test, standard=standard, vehicle=vehicle,
                               conditions=conditions, metrics={}, completed=False,
                               reason=reason)


def _steady_state(vehicle: Vehicle, v_x: float, *, a_y=None, delta=None):
    """The steady turn, or the reason there is none (a string)."""
    v_c = float(critical_speeds(vehicle.params))
    if not below_critical(v_x, v_c):
        return f"no steady state: v_x = {v_x:.6g} m/s is at or above the critical speed " \
               f"{v_c:.6g} m/s"
    try:
        ss = nonlinear_steady_state(vehicle, v_x, delta, a_y=a_y)
    except (NoSteadyStateError, CriticalSpeedError) as exc:
        return f"no steady state: {exc}"
    if not bool(np.all(ss.stable)):
        return f"no stable steady state at v_x = {v_x:.6g} m/s, a_y = {float(ss.a_y):.6g} m/s^2"
    return ss


def _crossing(t, y, level, start=0):
    """First time from index ``start`` on where ``y`` reaches ``level`` (linear interpolation)."""
    above = np.flatnonzero(y[start:] >= level)
    if above.size == 0:
        return math.nan
    k = start + int(above[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - y[k - 1]) / (y[k] - y[k - 1]) * (t[k] - t[k - 1]))


def _peak(t, y, level, start=0):
    """Time and value of the first local maximum from ``start`` above ``level``.

    Refined by a parabola through three samples; (nan, nan) when there is none
    (no overshoot).
    """
    s = y[start:]
    dy = np.diff(s)
    down = np.flatnonzero((dy[:-1] > 0) & (dy[1:] <= 0) & (s[1:-1] > level))
    if down.size == 0:
        return math.nan, math.nan
    k = start + int(down[0]) + 1
    y0, y1, y2 = y[k - 1], y[k], y[k + 1]
    h = t[k + 1] - t[k]
    if not np.isclose(t[k] - t[k - 1], h, rtol=1e-6):  # at a breakpoint: the sample itself
        return float(t[k]), float(y1)
    den = y0 - 2 * y1 + y2
    s_off = 0.5 * (y0 - y2) / den if den != 0 else 0.0
    return float(t[k] + s_off * h), float(y1 - 0.25 * (y0 - y2) * s_off)


def _run(vehicle, maneuver, dt, engine=None):
    """The run on the grid of step ``dt`` (:func:`simulate`), or the reason it diverged."""
    try:
        return simulate(vehicle, maneuver, timepts=time_grid([maneuver], dt), engine=engine)
    except DivergenceError as exc:
        return f"the run diverged: {exc}"


# -- ISO 7401 step steer ---------------------------------------------------------------------
def step_steer(vehicle: Vehicle, v_x: float = ISO7401_SPEED, *, a_y: float = 4.0,
               rise_time: float = 0.15, duration: float = 4.0,
               dt: float = 0.002) -> ProvingGroundResult:
    r"""ISO 7401 step steer: response times, overshoots, gains and the TB factor.

    The car drives straight at ``v_x``; from ``t = 0.5 s`` the steer rises
    linearly to the steer of the steady state of ``a_y``, its 10-90 % rise
    in ``rise_time``, and is held (ISO 7401:2011, the step steer input: 80
    km/h, steady-state :math:`a_y` 4 m/s^2, steer rise 10-90 % in 0.15 s or
    less, as we read it).

    Parameters
    ----------
    vehicle : Vehicle
        The car, with its tire law.
    v_x : float
        Speed [m/s]; default 80 km/h.
    a_y : float
        Steady-state lateral acceleration [m/s^2] that sets the steer
        amplitude (from the steady state: :func:`lazyveh_ctrl.nonlinear_steady_state`),
        in (0, 98.1].
    rise_time : float
        10-90 % rise time of the steer [s], in (0, 0.15] (the ramp lasts
        ``rise_time / 0.8``).
    duration : float
        Time simulated after the start of the steer [s], in (0, 60].
    dt : float
        Output step [s] on which the response times are read (linear
        interpolation; the peaks by a parabola through three samples).

    Returns
    -------
    ProvingGroundResult
        Metrics (the times from the 50 % point of the steer):
        ``response_time_r``, ``response_time_a_y`` (to 90 % of the
        steady-state value) [s]; ``peak_response_time_r``,
        ``peak_response_time_a_y`` [s] (nan without a peak); ``overshoot_r``,
        ``overshoot_a_y`` [1] (peak / steady state - 1, 0 without a peak);
        ``yaw_rate_gain`` [1/s], ``lateral_acceleration_gain`` [m/s^2/rad],
        ``sideslip`` (steady :math:`\beta`) [rad], ``tb_factor`` [s rad]
        (peak response time of r times the steady sideslip); beside them the
        chapter's lags ``tau_r``, ``tau_a_y`` [s] (:func:`lazyveh_ctrl.lag_times`,
        :math:`\tau = -G'(0)/G(0)` of the small-slip linear model) and
        ``response_time_r_first_order`` [s], what a first-order lag of time
        constant :math:`\tau_r` gives for the same ramp (Notes). No verdict:
        ISO 7401 measures, it does not judge.

    Raises
    ------
    OperatingPointError
        A bad speed, ``a_y``, ``rise_time``, ``duration`` or ``dt``.

    Notes
    -----
    A first-order lag :math:`G(s) = G(0)/(1 + \tau s)` driven by a ramp of
    duration :math:`T` reaches 90 % of its final value at
    :math:`t = \tau\ln(10\,\tau(e^{T/\tau} - 1)/T)` after the start of the
    ramp; the response time is that minus :math:`T/2`, and tends to
    :math:`\tau\ln 10` for a true step. A car whose yaw rate responds like
    its chapter lag (eqs. 1.44-1.47) has a response time near it.

    Examples
    --------
    >>> res = step_steer(Vehicle.from_preset("chapter"))
    >>> round(res["response_time_r"], 3), round(res["overshoot_r"], 3), round(res["tau_r"], 4)
    (0.235, 0.052, 0.0859)
    >>> res.passed is None   # ISO 7401 has no verdict
    True
    """
    test, standard = "iso7401-step", "ISO 7401:2011 step steer input (as we read it)"
    v = float(check_speed(v_x, "v_x", single=True))
    a = _check_range("a_y", a_y, "m/s^2", 98.1)
    rise = _check_range("rise_time", rise_time, "s", 0.15)
    span = _check_range("duration", duration, "s", 60.0)
    step = _check_range("dt", dt, "s", 0.05)
    ramp = rise / _RAMP_10_90
    t0 = 0.5
    cond = {"v_x": v, "a_y": a, "rise_time": rise, "ramp_time": ramp, "start": t0}
    ss = _steady_state(vehicle, v, a_y=a)
    if isinstance(ss, str):
        return _not_completed(test, standard, vehicle, cond, ss)
    d = float(ss.delta)
    cond["delta"] = d
    man = Maneuver.from_breakpoints(v_x=[(0.0, v)], delta=[(0.0, 0.0), (t0, 0.0),
                                                           (t0 + ramp, d)],
                                    duration=t0 + span, name="iso7401-step")
    resp = _run(vehicle, man, step)
    if isinstance(resp, str):
        return _not_completed(test, standard, vehicle, cond, resp)
    t = resp.time
    t50 = t0 + 0.5 * ramp
    start = int(np.searchsorted(t, t0))
    metrics = {}

    def add(name, value, unit, words):
        metrics[name] = Metric(name, float(value), unit, words)

    for sig, final in (("r", float(ss.r)), ("a_y", float(ss.a_y))):
        y = resp.outputs[sig]
        add(f"response_time_{sig}", _crossing(t, y, 0.9 * final, start) - t50, "s",
            f"from 50 % of the steer to 90 % of the steady-state {sig}")
        t_peak, y_peak = _peak(t, y, final, start)
        peak = math.isfinite(t_peak)
        add(f"peak_response_time_{sig}", t_peak - t50 if peak else math.nan, "s",
            f"from 50 % of the steer to the first peak of {sig} above its steady state")
        add(f"overshoot_{sig}", y_peak / final - 1 if peak else 0.0, "1",
            f"peak {sig} / steady-state {sig} - 1")
    add("yaw_rate_gain", float(ss.r) / d, "1/s", "steady-state r / delta")
    add("lateral_acceleration_gain", float(ss.a_y) / d, "m/s^2/rad", "steady-state a_y / delta")
    add("sideslip", float(ss.beta), "rad", "steady-state sideslip beta")
    add("tb_factor", metrics["peak_response_time_r"].value * float(ss.beta), "s rad",
        "peak response time of r x steady-state sideslip")
    tau = lag_times(vehicle, v)
    tau_r, tau_a = float(tau[1]), float(tau[3])
    add("tau_r", tau_r, "s", "the chapter's lag -G'(0)/G(0) of r (eqs. 1.44-1.47)")
    add("tau_a_y", tau_a, "s", "the chapter's lag -G'(0)/G(0) of a_y")
    first = (tau_r * math.log(10 * tau_r * math.expm1(ramp / tau_r) / ramp) - 0.5 * ramp
             if tau_r > 0 else math.nan)
    add("response_time_r_first_order", first, "s",
        "the response time of a first-order lag of time constant tau_r")
    norm = (("delta", resp.inputs["delta"] / d), ("r", resp.outputs["r"] / float(ss.r)),
            ("a_y", resp.outputs["a_y"] / float(ss.a_y)))
    curves = tuple(Curve("response", f"{sig} / steady state", t, y, "t [s]",
                         "response / steady state [-]") for sig, y in norm)
    return ProvingGroundResult(test=test, standard=standard, vehicle=vehicle, conditions=cond,
                               metrics=metrics, response=resp, curves=curves)


# -- ISO 7401 frequency response ---------------------------------------------------------------
#: Default frequencies of the simulated sine sweep [Hz] (ISO 7401's range, 1 Hz among them).
SWEEP_FREQUENCIES = (0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0)


def _sine_run(vehicle, v, amplitude, f, settle, points):
    """A sine steer of ``f`` [Hz] from straight driving: whole periods to settle, one to read.

    Returns the response and the complex ratios output/steer of ``r`` and ``a_y`` at
    ``f`` over the last period (the discrete Fourier coefficient of the samples), or the
    reason the run failed.
    """
    period = 1.0 / f
    n_settle = max(1, math.ceil(settle / period))
    n_total = n_settle + 1
    t = np.arange(n_total * points + 1) * (period / points)
    delta = amplitude * np.sin(2 * np.pi * f * t)
    man = Maneuver(t, np.full(t.size, v), delta, name=f"sine {f:g} Hz")
    try:
        resp = simulate(vehicle, man, timepts=t)
    except DivergenceError as exc:
        return f"the run diverged: {exc}"
    window = slice(n_settle * points, n_total * points)  # one period, endpoint excluded
    phasor = np.exp(-2j * np.pi * f * t[window])
    u = np.sum(delta[window] * phasor)
    ratios = {sig: np.sum(resp.outputs[sig][window] * phasor) / u for sig in ("r", "a_y")}
    return resp, ratios


def frequency_response(vehicle: Vehicle, v_x: float = ISO7401_SPEED, *, a_y: float = 4.0,
                       frequencies=SWEEP_FREQUENCIES,
                       points_per_period: int = 100) -> ProvingGroundResult:
    r"""ISO 7401 frequency response: gain and phase of r and a_y, closed form and sine sweep.

    ISO 7401:2011's continuous sinusoidal input (as we read it: 80 km/h, a
    steer amplitude giving a steady-state :math:`a_y` of 4 m/s^2, frequencies
    from 0.1 Hz up to at least 2 Hz). Two paths: the closed form
    ``ct.frequency_response`` of the small-slip plant (eq. 1.14,
    :func:`lazyveh_ctrl.lateral_plant`), from which the metrics are read;
    and a simulated sweep, one sine of the steer amplitude per frequency
    through :func:`lazyveh_ctrl.simulate` on the car's own plant (the
    saturating one for a Fiala or Pacejka tire), settled for whole periods
    (at least eight times the slowest decay time of the plant) and read over
    one more period by its Fourier coefficient. On the linear tire the two
    agree to the piecewise-linear sampling of the sine (a gain of
    :math:`\mathrm{sinc}^2(\pi/N)` at ``N`` points per period: 3e-4 at 100);
    on a saturating tire their difference is the tire's nonlinearity at that
    amplitude.

    Parameters
    ----------
    vehicle : Vehicle
    v_x : float
        Speed [m/s]; default 80 km/h.
    a_y : float
        Steady-state lateral acceleration [m/s^2] of the steer amplitude
        (:math:`\delta_0 = a_y / S_a` of the small-slip plant), in (0, 98.1].
    frequencies : sequence of float
        The sweep's frequencies [Hz], each in (0, 10].
    points_per_period : int
        Breakpoints of the sampled sine per period (8 to 1000).

    Returns
    -------
    ProvingGroundResult
        Metrics (closed form): ``resonance_frequency_r``,
        ``resonance_frequency_a_y`` [Hz] (the gain's maximum; nan if the
        gain only falls), ``peak_ratio_r``, ``peak_ratio_a_y`` [1] (gain
        there over the steady-state gain; 1 without a resonance),
        ``phase_lag_r_1hz``, ``phase_lag_a_y_1hz`` [rad] (minus the phase at
        1 Hz), ``bandwidth_r``, ``bandwidth_a_y`` [Hz] (where the gain first
        falls 3 dB below the steady-state gain; nan above 10 Hz); and
        the sweep's ``sweep_gain_error`` [1] (largest relative difference of
        its gains from the closed form) and ``sweep_phase_error`` [rad]
        (largest phase difference). Curves: the closed-form gains and
        phases, with the sweep's points. No verdict.

    Raises
    ------
    OperatingPointError
        A bad speed, ``a_y``, frequency or ``points_per_period``.
    """
    import control as ct
    from scipy.optimize import brentq, minimize_scalar

    from .plant import lateral_plant

    test, standard = "iso7401-sine", "ISO 7401:2011 continuous sinusoidal input (as we read it)"
    v = float(check_speed(v_x, "v_x", single=True))
    a = _check_range("a_y", a_y, "m/s^2", 98.1)
    freqs = np.atleast_1d(np.asarray(
        [_check_range("frequencies", f, "Hz", 10.0) for f in np.atleast_1d(frequencies)]))
    if freqs.size == 0:
        raise OperatingPointError("frequencies must hold at least one frequency [Hz], got "
                                  "none", argument="frequencies")
    if (isinstance(points_per_period, bool) or not isinstance(points_per_period, int | np.integer)
            or not 8 <= points_per_period <= 1000):
        raise OperatingPointError(f"points_per_period must be an integer from 8 to 1000, got "
                                  f"{points_per_period!r}", argument="points_per_period")
    cond = {"v_x": v, "a_y": a}
    ss = _steady_state(vehicle, v, a_y=a)  # the amplitude's a_y held in a steady turn
    if isinstance(ss, str):
        return _not_completed(test, standard, vehicle, cond, ss)
    plant = lateral_plant(vehicle, v)[["r", "a_y"], "delta"]
    gain0 = np.asarray(ct.dcgain(plant), dtype=float).ravel()
    amplitude = a / gain0[1]
    cond["delta"] = amplitude
    # one closed form on a dense grid that holds the sweep's frequencies (python-control
    # sorts its frequencies: they are found back by value)
    dense = np.unique(np.concatenate([np.logspace(-2, 1, 601), freqs]))
    resp = ct.frequency_response(plant, 2 * np.pi * dense)
    mag = resp.magnitude[:, 0] / gain0[:, None]
    phase = np.unwrap(resp.phase[:, 0], axis=-1)
    at = np.searchsorted(dense, freqs)
    metrics = {}

    def add(name, value, unit, words):
        metrics[name] = Metric(name, float(value), unit, words)

    def gain(sig_index, f):
        return abs(complex(plant(2j * np.pi * f)[sig_index, 0])) / gain0[sig_index]

    for i, sig in enumerate(("r", "a_y")):
        m = mag[i]
        k = int(np.argmax(m))
        if 0 < k < dense.size - 1:
            best = minimize_scalar(lambda lf, i=i: -gain(i, 10**lf), method="bounded",
                                   bounds=(math.log10(dense[k - 1]), math.log10(dense[k + 1])),
                                   options={"xatol": 1e-10})
            f_res, ratio = 10**best.x, -best.fun
        else:
            f_res, ratio = math.nan, 1.0
        add(f"resonance_frequency_{sig}", f_res, "Hz", f"frequency of the largest gain of {sig}")
        add(f"peak_ratio_{sig}", ratio, "1", f"largest gain of {sig} / steady-state gain")
        near = float(np.interp(1.0, dense, phase[i]))  # the unwrapped branch
        exact = np.angle(complex(plant(2j * np.pi)[i, 0]) / gain0[i])
        exact += 2 * np.pi * round((near - exact) / (2 * np.pi))
        add(f"phase_lag_{sig}_1hz", -exact, "rad", f"minus the phase of {sig} at 1 Hz")
        below = np.flatnonzero(m < 1 / math.sqrt(2))
        f_bw = (brentq(lambda f, i=i: gain(i, f) - 1 / math.sqrt(2), dense[below[0] - 1],
                       dense[below[0]], xtol=1e-12) if below.size and below[0] > 0 else math.nan)
        add(f"bandwidth_{sig}", f_bw, "Hz", f"-3 dB bandwidth of {sig} from its steady-state gain")
    gain_err, phase_err, shown = 0.0, 0.0, None
    sweep = {"r": [], "a_y": []}
    decay = float(np.min(np.abs(plant.poles().real)))
    for j, f in enumerate(freqs):
        run = _sine_run(vehicle, v, amplitude, float(f), 8.0 / decay, points_per_period)
        if isinstance(run, str):
            return _not_completed(test, standard, vehicle, cond, run)
        out, ratios = run
        if shown is None or abs(f - 1.0) < abs(shown[0] - 1.0):
            shown = (f, out)
        for i, sig in enumerate(("r", "a_y")):
            want = mag[i, at[j]] * gain0[i] * np.exp(1j * phase[i, at[j]])
            got = ratios[sig]
            sweep[sig].append(got / gain0[i])
            gain_err = max(gain_err, abs(abs(got) / abs(want) - 1))
            phase_err = max(phase_err, abs(np.angle(got / want)))
    add("sweep_gain_error", gain_err, "1",
        "largest relative gain difference, sweep vs closed form")
    add("sweep_phase_error", phase_err, "rad", "largest phase difference, sweep vs closed form")
    curves = []
    for i, sig in enumerate(("r", "a_y")):
        pts = np.asarray(sweep[sig])
        curves += [Curve("gain", f"{sig} closed form", dense, mag[i], "f [Hz]",
                         "gain / steady-state gain [-]"),
                   Curve("gain", f"{sig} sweep", freqs, np.abs(pts), "f [Hz]",
                         "gain / steady-state gain [-]", "o"),
                   Curve("phase", f"{sig} closed form", dense, np.degrees(phase[i]),
                         "f [Hz]", "phase [deg]"),
                   Curve("phase", f"{sig} sweep", freqs, np.degrees(np.angle(pts)), "f [Hz]",
                         "phase [deg]", "o")]
    cond["frequencies"] = "sweep " + ", ".join(f"{f:g}" for f in freqs) + " Hz"
    return ProvingGroundResult(test=test, standard=standard, vehicle=vehicle, conditions=cond,
                               metrics=metrics, response=shown[1], curves=tuple(curves))


# -- ISO 4138 steady-state circular driving ----------------------------------------------------
def steady_state_circle(vehicle: Vehicle, radius: float = 100.0, *, a_y_step: float = 0.1,
                        a_y_max: float | None = None,
                        steering_ratio: float | None = None) -> ProvingGroundResult:
    r"""ISO 4138 steady-state circular driving at constant radius: steer against a_y.

    ISO 4138:2021's constant-radius method (as we read it: a circle of 100 m
    by default, the speed increased in steps, the car settled on the circle
    at each): at each step the speed :math:`v_x = \sqrt{a_y R}` gives the
    wanted :math:`a_y` on the circle, and the steer is that of the car's
    steady turn there (:func:`lazyveh_ctrl.nonlinear_steady_state`, the
    linear or the saturating tire): each step settled exactly, solved
    rather than driven. The steps go up until the car can no longer hold
    the circle: the tire's limit :math:`a_y` (where an axle reaches its
    peak force), a steady state that turns unstable (an oversteering
    car's fold, or the critical speed of the linear tire), or ``a_y_max``.

    Parameters
    ----------
    vehicle : Vehicle
    radius : float
        Circle radius [m], in (0, 10000]; the standard's default 100 m.
    a_y_step : float
        Step of :math:`a_y` between speed steps [m/s^2], in (0, 1].
    a_y_max : float, optional
        Highest :math:`a_y` [m/s^2] tried; default the tire's limit (0.5 g,
        the chapter's range, for the linear tire).
    steering_ratio : float, optional
        Hand-wheel to road-wheel ratio [-] of the steering-wheel gradient, in
        [1, 50]; default the vehicle's ``steering_ratio`` (none: the gradient
        in road-wheel steer only).

    Returns
    -------
    ProvingGroundResult
        Metrics: ``understeer_gradient`` [rad/(m/s^2)], :math:`d\delta/da_y`
        at the lowest step (central differences; at constant radius it is
        the handling diagram's :math:`d(\delta - l\kappa)/da_y`, :math:`K l`
        of eq. (1.31) for the linear tire); ``a_y_gradient_sign_change``
        [m/s^2] (where :math:`d\delta/da_y` first changes sign: the car
        turns from understeer to oversteer; nan if it does not);
        ``a_y_held`` [m/s^2] and ``v_x_held`` [m/s], the last step held;
        ``a_y_limit`` [m/s^2], the tire's (inf for the linear law); with a
        steering ratio :math:`i_s`, ``steering_wheel_gradient`` [deg/g], the
        standard's steering-wheel understeer gradient
        :math:`i_s\,d\delta/da_y` in its own unit (degrees of hand wheel
        per g of 9.81 m/s^2: the one non-SI metric, as the standard reports
        it); curves of the steer and the gradient against :math:`a_y`.
        ``notes`` says why the steps ended. No verdict: ISO 4138 measures.

    Raises
    ------
    OperatingPointError
        A bad ``radius``, ``a_y_step`` or ``a_y_max``.
    """
    test, standard = "iso4138", "ISO 4138:2021 constant-radius steady-state circular driving " \
                                "(as we read it)"
    r_c = _check_range("radius", radius, "m", 1e4)
    step = _check_range("a_y_step", a_y_step, "m/s^2", 1.0)
    top = None if a_y_max is None else _check_range("a_y_max", a_y_max, "m/s^2", 98.1)
    ratio = _steering_ratio(vehicle, steering_ratio)
    diagram = handling_diagram(vehicle, 1.0, a_y=[0.0])
    a_lim = float(diagram.a_y_limit)
    if top is None:
        top = a_lim if math.isfinite(a_lim) else LINEAR_TIRE_A_Y
    cond = {"radius": r_c, "a_y_step": step, "a_y_max": top}
    if ratio is not None:
        cond["steering_ratio"] = ratio
    n = int(math.floor(min(top, a_lim) / step * (1 + 1e-12)))
    a = step * np.arange(1, n + 1)
    a = a[a < a_lim]
    notes = []
    if a.size < 3:
        return _not_completed(test, standard, vehicle, cond,
                              f"fewer than 3 steps of {step:g} m/s^2 below the limit a_y "
                              f"{min(top, a_lim):.6g} m/s^2")
    v = np.sqrt(a * r_c)
    v_c = float(critical_speeds(vehicle.params))
    ok = below_critical(v, v_c)
    if ok.sum() < 3:
        return _not_completed(test, standard, vehicle, cond,
                              f"the car holds the circle for fewer than 3 steps: from a_y = "
                              f"{a[int(ok.sum())]:.6g} m/s^2 on the speed is at or above the "
                              f"critical speed {v_c:.6g} m/s")
    ss = nonlinear_steady_state(vehicle, v[ok], a_y=a[ok])
    held = int(np.argmin(ss.stable)) if not np.all(ss.stable) else int(ok.sum())
    if held < ok.size:
        v_end = float(v[held])
        notes.append(f"the steady state on the circle turns unstable at a_y = {a[held]:.6g} "
                     f"m/s^2, v_x = {v_end:.6g} m/s" + (
                         f" (the critical speed {v_c:.6g} m/s)" if not ok[held] else
                         " (an oversteering car's fold)"))
    elif a[-1] + step > a_lim:
        notes.append(f"the next step passes the tire's limit a_y {a_lim:.6g} m/s^2")
    else:
        notes.append(f"a_y_max = {top:.6g} m/s^2 reached")
    if held < 3:
        return _not_completed(test, standard, vehicle, cond,
                              "the car holds the circle for fewer than 3 steps: " + notes[0])
    a, v, delta = a[:held], v[:held], np.asarray(ss.delta)[:held]
    grad = np.gradient(delta, a, edge_order=2)
    metrics = {}

    def add(name, value, unit, words):
        metrics[name] = Metric(name, float(value), unit, words)

    add("understeer_gradient", grad[1], "rad/(m/s^2)",
        f"d delta / d a_y at a_y = {a[1]:.6g} m/s^2 (K l for the linear tire)")
    if ratio is not None:
        add("steering_wheel_gradient", ratio * math.degrees(grad[1]) * GRAVITY, "deg/g",
            f"steering_ratio {ratio:g} x d delta / d a_y, in degrees of hand wheel per g")
    flip = np.flatnonzero(np.sign(grad[1:]) != np.sign(grad[:-1]))
    if flip.size:
        k = int(flip[0])
        a_flip = float(a[k] + (a[k + 1] - a[k]) * grad[k] / (grad[k] - grad[k + 1]))
    else:
        a_flip = math.nan
    add("a_y_gradient_sign_change", a_flip, "m/s^2",
        "a_y where d delta / d a_y first changes sign (understeer to oversteer)")
    add("a_y_held", a[-1], "m/s^2", "the largest a_y of a step held on the circle")
    add("v_x_held", v[-1], "m/s", "its speed")
    add("a_y_limit", a_lim, "m/s^2", "the tire's limit a_y (inf: the linear law)")
    curves = (Curve("steer", "delta", a, np.degrees(delta), "a_y [m/s^2]", "delta [deg]"),
              Curve("gradient", "d delta / d a_y", a, np.degrees(grad), "a_y [m/s^2]",
                    "d delta / d a_y [deg/(m/s^2)]"))
    return ProvingGroundResult(test=test, standard=standard, vehicle=vehicle, conditions=cond,
                               metrics=metrics, curves=curves, notes=tuple(notes))


# -- FMVSS 126 sine with dwell ------------------------------------------------------------------
#: FMVSS 126's sine with dwell (S7.7): frequency [Hz] and dwell [s].
SINE_WITH_DWELL = {"frequency": 0.7, "dwell": 0.5}
#: Hand-wheel numbers of FMVSS 126 [deg, deg/s]: the slowly increasing steer's rate and
#: end (S7.6), the sine with dwell's largest amplitude and its cap (S7.7.4), and the
#: hand-wheel angle whose first crossing is the beginning of steer, BOS (S7.11.6).
_HAND_WHEEL = {"rate": 13.5, "end": 270.0, "amplitude": 270.0, "cap": 300.0, "bos": 5.0}
#: Where A comes from (:func:`sine_with_dwell`'s ``a_from``): the regression on the slowly
#: increasing steer (S7.6.1, the regulation's procedure), or the steady state of 0.3 g.
A_FROM = FMVSS126_A_FROM
#: The slowly increasing steer is taken as quasi-steady (its lead over the steady steer is
#: rate x tau_a, eq. 1.47) when its slowest mode has decayed to exp(-3), 5 %, by the time
#: the regression's band begins (0.1 g).
_QUASI_STEADY_DECAYS = 3.0


def _dwell_steer(amplitude, t_b, f, dwell, points):
    """Breakpoints ``(t, delta)`` of one sine with dwell from ``t_b`` (S7.7)."""
    period = 1.0 / f
    n1 = int(round(0.75 * points))
    tau1 = np.linspace(0.0, 0.75 * period, n1 + 1)
    tau2 = np.linspace(0.75 * period, period, int(round(0.25 * points)) + 1)
    t = np.concatenate([t_b + tau1, t_b + tau2 + dwell])
    d = np.concatenate([amplitude * np.sin(2 * np.pi * f * tau1),
                        amplitude * np.sin(2 * np.pi * f * tau2)])
    d[-1] = 0.0
    return t, d


def _beginning_of_steer(t, d, threshold):
    """S7.11.6: the first time the steer ``d`` (breakpoints, linear between) reaches ``threshold``.

    ``None`` when it never does (an amplitude below the threshold).
    """
    k = np.flatnonzero(d >= threshold)
    if k.size == 0:
        return None
    k = int(k[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (threshold - d[k - 1]) / (d[k] - d[k - 1]) * (t[k] - t[k - 1]))


def _lateral_displacement(t, v, v_y, psi, big_y, i0, i1):
    r"""S5.2.3, S7.11.9: :math:`\iint a_y\,dt` from sample ``i0`` (BOS) to ``i1``.

    The lateral velocity :math:`\int a_y\,dt = v_y + v_x\psi` (constant :math:`v_x`:
    :math:`a_y = \dot v_y + v_x r`) is zeroed at BOS, and so is its integral. That
    integral is the engine's :math:`Y` (the exact quadrature of
    :math:`v_x\sin\psi + v_y\cos\psi`) plus the trapezoidal integral of the small
    difference :math:`v_x(\psi - \sin\psi) + v_y(1 - \cos\psi)`, of third order in
    :math:`\psi`.
    """
    span = slice(i0, i1 + 1)
    rest = v * (psi[span] - np.sin(psi[span])) + v_y[span] * (1.0 - np.cos(psi[span]))
    return float(big_y[i1] - big_y[i0] + np.trapezoid(rest, t[span])
                 - (v_y[i0] + v * psi[i0]) * (t[i1] - t[i0]))


def _first_peak_after(t, y, t_from, sign):
    """The first extremum of ``sign * y`` after ``t_from`` (a parabola through 3 samples)."""
    start = int(np.searchsorted(t, t_from))
    t_p, y_p = _peak(t, sign * y, 0.0, start)
    return t_p, sign * y_p


def sine_with_dwell(vehicle: Vehicle, v_x: float = ISO7401_SPEED, *,
                    steering_ratio: float | None = None, steer_rate: float | None = None,
                    a_from: str = "ramp", multiples=None, points: int = 100,
                    dt: float = 0.005, engine: str | None = None) -> ProvingGroundResult:
    r"""FMVSS 126: slowly increasing steer, then the sine with dwell and its three criteria.

    49 CFR 571.126, with the clause of GB/T 30677-2014 that says the same in
    brackets (the CFR's text itself could not be read here; Notes, Sources):

    * S7.6 [7.6.1], slowly increasing steer: at 80 km/h the hand wheel turns
      at 13.5 deg/s until about 0.5 g (here: to 270 deg, or sooner once the
      fit's band is covered). S7.6.1 [7.6.2]: **A** is the steering-wheel
      angle that produces 0.3 g, by linear regression of the run; here a
      straight line of steer against :math:`a_y` fitted between 0.1 g and
      0.375 g (that band is ours: neither text read names one; ``g`` is the
      package's 9.81 m/s^2). The regulation averages six runs, both
      directions, to 0.1 deg: the model is mirror symmetric, one run serves.
    * S7.7 [7.7.3-7.7.6], sine with dwell: at 80 km/h a 0.7 Hz sine whose
      second peak is held for 500 ms, then back to 0; amplitudes from 1.5 A
      in steps of 0.5 A up to the larger of 6.5 A and 270 deg of hand wheel
      (300 deg when 6.5 A is more than that; no run above the last).
    * S7.11.6 [7.10.7]: the beginning of steer (BOS) is the first instant
      the hand-wheel angle reaches 5 deg (interpolated); S7.11.7 [7.10.8]:
      the completion of steer (COS) is when it is back to zero.
    * S5.2.1 [5.1.2]: the yaw rate 1.0 s after COS at most 35 % of the
      first yaw-rate peak after the steer changes sign; S5.2.2 [5.1.3]:
      1.75 s after COS at most 20 %; S7.11.8 [7.10.9]: that peak is the
      first local one the steer's reversal produces.
    * S5.2.3 [5.1.4-5.1.6, 7.10.10]: the lateral displacement 1.07 s after
      BOS at least 1.83 m (a vehicle of 3500 kg or less; 1.52 m above, the
      mass standing for the GVWR), for the runs of 5 A or more (S5.2: "but
      limited as provided in S7.7.4": a last run held to 300 deg counts
      when 6.5 A is more); it is the
      double integral of the lateral acceleration at the mass centre from
      BOS, the lateral velocity and the displacement zeroed there
      (:math:`\iint a_y\,dt`, not the offset :math:`Y` from the straight
      path, from which it differs at third order in :math:`\psi`).

    The model's data need no filtering (S7.11.1-S7.11.3's filters are
    phaseless) or zeroing, and its car drives the model's constant speed
    (the regulation's coasts).

    The regulation's hand-wheel angles are read through the steering ratio
    (``steering_ratio``, else the vehicle's, else
    :data:`DEFAULT_STEERING_RATIO` with a note). A and every ratio are the
    same for any ratio at a given road-wheel steer rate; the 13.5 deg/s, the
    270 and 300 deg bounds and the 5 deg of BOS depend on it.

    Parameters
    ----------
    vehicle : Vehicle
    v_x : float
        Speed [m/s]; default 80 km/h.
    steering_ratio : float, optional
        Hand-wheel to road-wheel ratio [-] the hand-wheel numbers are read
        through, in [1, 50]; default the vehicle's ``steering_ratio``, else
        :data:`DEFAULT_STEERING_RATIO` (16).
    steer_rate : float, optional
        The slowly increasing steer's road-wheel rate [rad/s], in (0, 1];
        default 13.5 deg/s of hand wheel through ``steering_ratio``.
    a_from : {'ramp', 'steady'}
        The A the amplitudes are multiples of: ``'ramp'`` (default), S7.6.1's
        regression on the slowly increasing steer, which lags the steady state
        (see Notes); ``'steady'``, the steer of the steady 0.3 g turn
        (:func:`lazyveh_ctrl.nonlinear_steady_state`), what the ramp measures
        when it is slow enough.
    multiples : sequence of float, optional
        The sine-with-dwell amplitudes in units of A, each in (0, 20]
        (default the regulation's series, S7.7); for a study of a few runs.
    points : int
        Breakpoints per period of the sampled sine (20 to 1000).
    dt : float
        Output step [s], in (0, 0.05]; BOS, BOS + 1.07 s, COS + 1 s and
        COS + 1.75 s are breakpoints of the steer, so they are samples.
    engine : str, optional
        The engine of :func:`lazyveh_ctrl.simulate` (default its own choice).

    Returns
    -------
    ProvingGroundResult
        Metrics: ``steer_0_3g`` [rad], A from the slowly increasing steer;
        ``steer_0_3g_steady`` [rad], the steady-state steer of 0.3 g;
        ``steer_0_3g_qss`` [rad], A less the ramp's lead rate x
        :math:`\tau_{a_y}` (nan when the ramp is not quasi-steady, Notes);
        ``yaw_ratio_1s``, ``yaw_ratio_1_75s`` [1], the largest over the
        runs; ``lateral_displacement`` [m], the smallest over the runs of 5 A
        or more; ``largest_amplitude`` [rad]; ``runs``. Conditions: ``A``,
        the one used, and ``a_from``. Verdicts S5.2.1, S5.2.2, S5.2.3
        (``where``: the run's amplitude in A). ``response``: the runs
        (multi-trace, one per amplitude).

    Raises
    ------
    OperatingPointError
        A bad speed, ``steering_ratio``, ``steer_rate``, ``points`` or ``dt``.
    OptionError
        An ``a_from`` not in :data:`A_FROM`.

    Notes
    -----
    The slowly increasing steer leads :math:`a_y` by the chapter's lag: after
    its transient the ramp's :math:`a_y` is the steady one of the steer
    :math:`\delta - \dot\delta\,\tau_{a_y}` (eq. 1.47), so A exceeds the
    steady steer by about :math:`\dot\delta\,\tau_{a_y}`: 10 % for the chapter
    car at 13.5 deg/s and a ratio of 16. A car whose slowest mode has not
    decayed (by three decay times) before the ramp reaches
    0.1 g is not quasi-steady at all: the oversteer demo near its critical
    speed gets an A three times its steady steer, and with it amplitudes that
    move it past 1.83 m; from the steady A (``a_from='steady'``) it fails
    S5.2.3. A regulation that scales its test by a measured A lets a lazy
    car scale its own test up.

    Sources. 49 CFR 571.126, FMVSS No. 126, Electronic stability control
    systems for light vehicles (S5.2, S7.6, S7.7, S7.11): the stored copies
    searched here (ecfr.io, law.cornell.edu, the GPO's 2007 edition) give only
    their beginning. Every value above is as GB/T 30677-2014, Performance
    requirements and testing methods for electronic stability control system
    (ESC) for light vehicles (ACEA translation, April 2015; 5.1.1-5.1.6, 7.6,
    7.7, 7.10), states it, and as two public notes quoting the eCFR give it.
    GB/T 30677 is modified from UN GTR No. 8, which carries FMVSS 126's test,
    and states A at 3.0 m/s^2 where FMVSS 126 says 0.3 g. The clause numbers
    S5.2.1-S5.2.3 and S7.11.8 are the notes'; the other S7.6, S7.7 and S7.11
    numbers are ours, from GB/T 30677's order (its 7.10.9 is S7.11.8).
    """
    test, standard = "fmvss126", "FMVSS 126, 49 CFR 571.126 S5.2, S7.6, S7.7, S7.11"
    v = float(check_speed(v_x, "v_x", single=True))
    ratio = _steering_ratio(vehicle, steering_ratio)
    check_option("a_from", a_from, A_FROM)
    notes = []
    if ratio is None:
        ratio = DEFAULT_STEERING_RATIO
        notes.append(f"the hand-wheel numbers read through an assumed steering ratio "
                     f"{ratio:g}: the vehicle has no steering_ratio (a key of the [vehicle] "
                     f"table); A and the yaw-rate ratios do not depend on it")
    rate = (math.radians(_HAND_WHEEL["rate"]) / ratio if steer_rate is None else
            _check_range("steer_rate", steer_rate, "rad/s", 1.0))
    step = _check_range("dt", dt, "s", 0.05)
    if isinstance(points, bool) or not isinstance(points, int | np.integer) or \
            not 20 <= points <= 1000:
        raise OperatingPointError(f"points must be an integer from 20 to 1000, got {points!r}",
                                  argument="points")
    given = None if multiples is None else np.asarray(
        [_check_range("multiples", x, "A", 20.0) for x in np.atleast_1d(multiples)])
    if given is not None and given.size == 0:
        raise OperatingPointError("multiples must hold at least one amplitude [A], got none",
                                  argument="multiples")
    g = GRAVITY
    cond = {"v_x": v, "steering_ratio": ratio, "steer_rate": rate, "a_from": a_from}
    ss = _steady_state(vehicle, v, a_y=0.3 * g)
    if isinstance(ss, str):
        return _not_completed(test, standard, vehicle, cond, f"no steer gives 0.3 g: {ss}")
    # S7.6: the slowly increasing steer, to the hand wheel's 270 deg; it ends sooner once
    # its steer is past 0.375 g (1.25 times the steady steer, plus the lag's lead of the
    # steer over a_y, rate tau_a eq. 1.47): the fit reads 0.1-0.375 g only
    end = math.radians(_HAND_WHEEL["end"]) / ratio
    top_ss = _steady_state(vehicle, v, a_y=0.375 * g)
    tau_a = float(lag_times(vehicle, v)[3])
    if not isinstance(top_ss, str):
        lead = 3.0 * rate * max(tau_a, 0.0)
        end = min(end, 1.25 * float(top_ss.delta) + lead)
    slow = Maneuver.from_breakpoints(v_x=[(0.0, v)], delta=[(0.0, 0.0), (end / rate, end)],
                                     name="slowly increasing steer")
    run = _run(vehicle, slow, 0.01, engine)
    if isinstance(run, str):
        return _not_completed(test, standard, vehicle, cond, f"slowly increasing steer: {run}")
    a_y, d = run.outputs["a_y"], run.inputs["delta"]
    rising = np.maximum.accumulate(a_y) <= a_y  # the rising part, before any fall
    band = rising & (a_y >= 0.1 * g) & (a_y <= 0.375 * g)
    if np.count_nonzero(band) < 3 or not np.any(rising & (a_y >= 0.375 * g)):
        return _not_completed(test, standard, vehicle, cond,
                              f"the slowly increasing steer does not reach 0.375 g (largest "
                              f"a_y {float(np.max(a_y)):.4g} m/s^2)")
    slope, intercept = np.polyfit(a_y[band], d[band], 1)
    ramp_a = float(slope * 0.3 * g + intercept)
    # quasi-steady when the slowest mode of the small-slip plant has decayed by the band
    decay = float(np.min(np.abs(np.linalg.eigvals(state_matrices(vehicle.params, v)[0]).real)))
    t_band = float(run.time[np.flatnonzero(band)[0]])
    quasi_steady = decay * t_band >= _QUASI_STEADY_DECAYS
    if not quasi_steady:
        notes.append(f"the slowly increasing steer is not quasi-steady for this car: its "
                     f"slowest mode decays in {1 / decay:.3g} s and the ramp reaches 0.1 g "
                     f"{t_band:.3g} s after it starts; its A is {ramp_a / float(ss.delta):.3g} "
                     f"times the steady steer of 0.3 g (a_from='steady' takes the steady one)")
    big_a = ramp_a if a_from == "ramp" else float(ss.delta)
    cond["A"] = big_a
    # S7.7: the sine with dwell at 1.5 A, 2 A, ... up to max(6.5 A, 270 deg of hand wheel),
    # or 300 deg when 6.5 A is more; no run above the last (S7.7.2-S7.7.4)
    f, dwell = SINE_WITH_DWELL["frequency"], SINE_WITH_DWELL["dwell"]
    hand = math.radians(_HAND_WHEEL["amplitude"]) / ratio
    cap = math.radians(_HAND_WHEEL["cap"]) / ratio
    capped = 6.5 * big_a > cap * (1 + 1e-12)
    if given is None:
        top = cap if capped else max(6.5 * big_a, hand)
        multiples = np.arange(1.5, top / big_a * (1 + 1e-12), 0.5)
        amplitudes = multiples * big_a
        if amplitudes[-1] < top * (1 - 1e-9):
            amplitudes = np.append(amplitudes, top)
        multiples = amplitudes / big_a
    else:
        multiples, amplitudes = given, given * big_a
    t_b = 0.5  # the steer starts; BOS is where it reaches 5 deg of hand wheel
    cos_t = t_b + 1.0 / f + dwell
    threshold = math.radians(_HAND_WHEEL["bos"]) / ratio
    mans, bos = [], []
    for amp, mult in zip(amplitudes, multiples, strict=True):
        t, dd = _dwell_steer(float(amp), t_b, f, dwell, points)
        b = _beginning_of_steer(t, dd, threshold)
        if b is None:
            b = t_b
            notes.append(f"the run of {mult:.3g} A stays below the {_HAND_WHEEL['bos']:g} deg "
                         f"of hand wheel that mark BOS: its BOS is taken at the start of steer")
        bos.append(b)
        # BOS and BOS + 1.07 s as breakpoints on the sampled sine (the steer unchanged)
        marks = np.array([b, b + 1.07])
        tt = np.concatenate([[0.0], t, marks, [cos_t + 1.0, cos_t + 1.75, cos_t + 2.0]])
        dd = np.concatenate([[0.0], dd, np.interp(marks, t, dd), [0.0, 0.0, 0.0]])
        order = np.argsort(tt, kind="stable")
        tt, dd = tt[order], dd[order]
        keep = np.concatenate([[True], np.diff(tt) > 1e-12])
        mans.append(Maneuver(tt[keep], np.full(int(keep.sum()), v), dd[keep],
                             name=f"sine with dwell {mult:.4g}A"))
    try:
        resp = simulate(vehicle, mans, timepts=time_grid(mans, step), engine=engine)
    except DivergenceError as exc:
        return _not_completed(test, standard, vehicle, cond, f"sine with dwell: the run "
                                                               f"diverged: {exc}")
    t = resp.time

    def sample(c):
        return int(np.argmin(np.abs(t - c)))

    at_1, at_175 = sample(cos_t + 1.0), sample(cos_t + 1.75)
    ratio_1, ratio_175, shift = [], [], []
    curves = []
    for k in range(amplitudes.size):
        r = resp.outputs["r"][k]
        _, r_peak = _first_peak_after(t, r, t_b + 0.5 / f, -1.0)
        if not math.isfinite(r_peak):  # no peak: |r| grows on (a spin); the largest in steer
            r_peak = float(np.min(r[(t > t_b + 0.5 / f) & (t <= cos_t)]))
        ratio_1.append(r[at_1] / r_peak)
        ratio_175.append(r[at_175] / r_peak)
        out = resp.outputs
        shift.append(abs(_lateral_displacement(t, v, out["v_y"][k], out["psi"][k], out["Y"][k],
                                               sample(bos[k]), sample(bos[k] + 1.07))))
        curves.append(Curve("yaw rate", f"{multiples[k]:.3g} A", t - t_b, r,
                            "t - start of steer [s]", "r [rad/s]"))
    ratio_1, ratio_175, shift = map(np.asarray, (ratio_1, ratio_175, shift))
    curves += [Curve("ratios", "r(COS + 1 s) / peak", multiples, ratio_1, "amplitude [A]",
                     "yaw-rate ratio [-]", "o-"),
               Curve("ratios", "r(COS + 1.75 s) / peak", multiples, ratio_175,
                     "amplitude [A]", "yaw-rate ratio [-]", "s-")]
    metrics = {}

    def add(name, value, unit, words):
        metrics[name] = Metric(name, float(value), unit, words)

    add("steer_0_3g", ramp_a, "rad", "A: the slowly increasing steer's steer of 0.3 g (S7.6.1)")
    add("steer_0_3g_qss", ramp_a - rate * tau_a if quasi_steady else math.nan, "rad",
        "A less the ramp's lead rate x tau_a of the chapter's lag (eq. 1.47); nan: the ramp "
        "is not quasi-steady")
    add("steer_0_3g_steady", float(ss.delta), "rad", "the steady-state steer of 0.3 g")
    i1, i2 = int(np.argmax(ratio_1)), int(np.argmax(ratio_175))
    add("yaw_ratio_1s", ratio_1[i1], "1", "largest r(COS + 1.0 s) / first peak (S5.2.1)")
    add("yaw_ratio_1_75s", ratio_175[i2], "1", "largest r(COS + 1.75 s) / first peak (S5.2.2)")
    # S5.2: the runs commanded at 5 A or more, "limited as provided in S7.7.4": a final run
    # held to 300 deg stands for them when 6.5 A is more
    responsive = (multiples >= 5.0 - 1e-9) | (capped & (amplitudes >= cap * (1 - 1e-12)))
    heavy = vehicle.mass > FMVSS126_LIMITS["heavy_mass"]
    y_min = FMVSS126_LIMITS["lateral_displacement_heavy" if heavy else "lateral_displacement"]
    verdicts = [
        Verdict("yaw_ratio_1s", ratio_1[i1], FMVSS126_LIMITS["yaw_ratio_1s"], "1", "max",
                bool(ratio_1[i1] <= FMVSS126_LIMITS["yaw_ratio_1s"]), "S5.2.1",
                f"{multiples[i1]:.3g} A"),
        Verdict("yaw_ratio_1_75s", ratio_175[i2], FMVSS126_LIMITS["yaw_ratio_1_75s"], "1",
                "max", bool(ratio_175[i2] <= FMVSS126_LIMITS["yaw_ratio_1_75s"]), "S5.2.2",
                f"{multiples[i2]:.3g} A")]
    if responsive.any():
        j = int(np.flatnonzero(responsive)[np.argmin(shift[responsive])])
        add("lateral_displacement", shift[j], "m",
            "smallest double integral of a_y 1.07 s after BOS, runs of 5 A or more (S5.2.3)")
        verdicts.append(Verdict("lateral_displacement", shift[j], y_min, "m", "min",
                                bool(shift[j] >= y_min), "S5.2.3", f"{multiples[j]:.3g} A"))
    add("largest_amplitude", amplitudes[-1], "rad", "the largest sine-with-dwell amplitude")
    add("runs", amplitudes.size, "1", "sine-with-dwell runs")
    return ProvingGroundResult(test=test, standard=standard, vehicle=vehicle, conditions=cond,
                               metrics=metrics, verdicts=tuple(verdicts), response=resp,
                               curves=tuple(curves), notes=tuple(notes))


# -- ISO 3888-2 obstacle avoidance ------------------------------------------------------------
#: The track of ISO 3888-2:2011, Table 1 (as we read it; cross-checked with Project
#: Chrono's ``demo_VEH_HMMWV_DoubleLaneChange.cpp``): per section its length [m] and its
#: width as ``(factor, add)`` of the vehicle width W [m] (``None``: a gap without cones),
#: 61 m in all. Section 3 lies 1 m to the left of section 1 (the gap between the lane
#: edges); section 5 (3 m wide) is aligned with section 1's right edge.
ISO3888_2_SECTIONS = ((12.0, (1.1, 0.25)), (13.5, None), (11.0, (1.0, 1.0)), (12.5, None),
                      (12.0, (0.0, 3.0)))
#: Lateral gap between section 1's left edge and section 3's right edge [m].
ISO3888_2_OFFSET = 1.0
#: Straight driving before section 1 and after section 5 in the run [m].
_APPROACH, _EXIT = 20.0, 20.0


def iso3888_2_gates(width: float) -> tuple:
    """The gates of ISO 3888-2 for a vehicle of ``width`` [m] (:data:`ISO3888_2_SECTIONS`).

    Returns
    -------
    tuple of (x_start, x_end, y_right, y_left)
        Each coned section [m]: from section 1's entry along the track, and its
        right and left edge (y to the left, section 1 centred on y = 0).
    """
    (l1, (f1, c1)), (l2, _), (l3, (f3, c3)), (l4, _), (l5, (f5, c5)) = ISO3888_2_SECTIONS
    w1, w3, w5 = f1 * width + c1, f3 * width + c3, f5 * width + c5
    x3 = l1 + l2
    x5 = x3 + l3 + l4
    return ((0.0, l1, -w1 / 2, w1 / 2),
            (x3, x3 + l3, w1 / 2 + ISO3888_2_OFFSET, w1 / 2 + ISO3888_2_OFFSET + w3),
            (x5, x5 + l5, -w1 / 2, -w1 / 2 + w5))


def _s_curve(shift: float, length: float):
    """Three clothoids 0 -> k -> -k -> 0 whose chord is ``length`` along x and ``shift`` across.

    The unit S of arc length 1 and peak curvature theta has its end at
    (h(theta), g(theta)); the S of ``length`` is that scaled, so theta solves
    g/h = shift/length (brentq) and the arc length is length / h(theta).
    """
    from scipy.optimize import brentq

    from .roads import Clothoid, Line, Road

    if shift == 0.0:
        return (Line(length),)

    def end(theta):
        unit = Road((Clothoid(0.25, 0.0, theta), Clothoid(0.5, theta, -theta),
                     Clothoid(0.25, -theta, 0.0)))
        x, y = unit.position(1.0)
        return float(x), float(y)

    ratio = abs(shift) / length
    # the unit S's peak heading is theta / 4: up to 1 rad at theta = 4 (a chord ratio ~0.23)
    theta = math.copysign(brentq(lambda th: end(th)[1] / end(th)[0] - ratio, 0.0, 4.0,
                                 xtol=1e-13), shift)
    arc = length / end(theta)[0]
    k = theta / arc
    return (Clothoid(0.25 * arc, 0.0, k), Clothoid(0.5 * arc, k, -k),
            Clothoid(0.25 * arc, -k, 0.0))


#: The share of a gate's margin (half its width less half the car's) the path's S-curves
#: use inside a gate: the rest is left to the footprint's yaw and the tracking error.
_MARGIN_SHARE = 0.5


def _s_share(fraction: float) -> float:
    """Where the small-angle unit S (:func:`_s_curve`) has moved ``fraction`` of its shift.

    Its offset over the shift is 16 s^3 / 3 on the first quarter, and the S is point
    symmetric about its middle; solved by brentq on [0, 0.5].
    """
    from scipy.optimize import brentq

    def f(u):
        if u <= 0.25:
            return 16.0 * u**3 / 3.0
        w = u - 0.25  # heading theta/8 + theta (w - 2 w^2), integrated; theta = 8 h
        return 1.0 / 12.0 + 8.0 * (w / 8.0 + w**2 / 2.0 - 2.0 * w**3 / 3.0)

    return brentq(lambda u: f(u) - fraction, 0.0, 0.5, xtol=1e-14)


def iso3888_2_road(width: float):
    """The path through the gates of ISO 3888-2 (:func:`iso3888_2_gates`) for a car of ``width``.

    Lines along each coned section's centre line, joined by clothoid S-curves
    (:func:`_s_curve`, from one centre line to the next) that begin inside the gate
    they leave and end inside the gate they enter, where the path has moved off the
    centre line by :data:`_MARGIN_SHARE` of that gate's margin (half its width less
    half the car's): the longest S that keeps the path so near the centre lines
    within the gates, and so the lowest curvature of this family. The second S starts
    no sooner than the first ends. A straight of 20 m before and after.

    Returns
    -------
    Road
        Starting 20 m before section 1 (x = 0 at its entry).
    """
    from .roads import Line, Road, Start

    gates = iso3888_2_gates(width)
    centre = [(g[2] + g[3]) / 2 for g in gates]
    margin = [_MARGIN_SHARE * ((g[3] - g[2]) - width) / 2 for g in gates]
    spans = []
    for a, b in ((0, 1), (1, 2)):
        shift = centre[b] - centre[a]
        fa, fb = (_s_share(m / abs(shift)) for m in (margin[a], margin[b]))
        length = (gates[b][0] - gates[a][1]) / (1.0 - fa - fb)
        spans.append([gates[a][1] - fa * length, gates[b][0] + fb * length, shift])
    spans[1][0] = max(spans[1][0], spans[0][1])
    (x0, x1, h1), (x2, x3, h2) = spans
    segments = [Line(_APPROACH + x0), *_s_curve(h1, x1 - x0)]
    if x2 > x1:
        segments.append(Line(x2 - x1))
    segments += [*_s_curve(h2, x3 - x2), Line(gates[2][1] - x3 + _EXIT)]
    return Road(tuple(segments), Start(-_APPROACH, centre[0], 0.0), name="iso3888-2")


#: Clearance the best line keeps from every gate edge with the footprint its design
#: predicts [m]: what is left for the tracking error and the small-angle design.
BEST_LINE_MARGIN = 0.05
#: The best line's curvature is piecewise linear in arc length (clothoids) between knots
#: this far apart [m], from 10 m before section 1 to 13 m after section 5; the design
#: reads it every ``_BEST_STEP`` of arc length [m].
_BEST_KNOT_SPACING, _BEST_STEP = 2.0, 0.1
_BEST_BEFORE, _BEST_AFTER = 10.0, 13.0
#: Stations per gate (its first and last cones among them) at which the footprint's
#: corners and the middles of its long sides are kept inside; linear programmes solved,
#: the first in small angles, each next linearised about the last one's line.
_BEST_STATIONS, _BEST_PASSES = 9, 2


def iso3888_2_best_road(vehicle: Vehicle, v_x: float, *, plant: Vehicle | None = None,
                        margin: float = BEST_LINE_MARGIN):
    r"""The best line through the gates of ISO 3888-2 for ``vehicle`` at ``v_x``.

    The path a test driver looks for, the one that asks the least of the car:
    a linear programme (HiGHS) on the curvatures at knots 2 m apart (the
    curvature linear between them: clothoids, a G2 road) and the lateral
    position of the straight approach, that minimises the peak use of the
    car,

    .. math::

        u = \max_t \max\left(\frac{|\dot\delta(t)|}{\dot\delta_{max}},
        \frac{v_x^2|\kappa|}{a_{y,max}}\right),

    the steer rate that the inverse law (the exact inverse of the small-slip
    plant of ``vehicle``, eq. 1.14: :math:`a_y = v_x^2\kappa` on the path)
    asks against the steer-rate limit (the plant's actuator's, at most
    :data:`~lazyveh_ctrl.core.conventions.DELTA_RATE_MAX`, as
    :func:`lazyveh_ctrl.follow_road` enforces), and for a saturating tire the
    lateral acceleration against the tire's limit
    (:func:`lazyveh_ctrl.feasibility.a_y_limit`; the linear tire has none).
    The footprint is laid on the path with the yaw
    :math:`\psi = \theta - \beta` of that inverse run, and its corners and the
    middles of its long sides keep ``margin`` from every gate edge at nine
    stations per gate; the heading is back to zero 13 m after section 5.
    The programme is linear in the knot curvatures: solved once in small
    angles, then once more with the path and the footprint linearised about
    that line; the verdict of :func:`obstacle_avoidance` is the exact
    simulation's. The design ignores the actuator's delay and lag.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model, with ``width`` and the overhangs.
    v_x : float
        Entry speed [m/s].
    plant : Vehicle, optional
        The simulated car, whose limits the line spares; default ``vehicle``.
    margin : float
        Clearance kept from the gate edges [m], in [0, 0.2].

    Returns
    -------
    road : Road or None
        Starting 20 m before section 1 (None: the programme has no solution,
        the gates cannot be kept with ``margin``).
    use : float
        The line's peak use of the car :math:`u` [-] (above 1 the car cannot
        follow it without reaching a limit).

    Raises
    ------
    VehicleParameterError
        The vehicle has no ``width``, ``front_overhang`` or ``rear_overhang``.
    OperatingPointError
        A bad speed or margin.
    """
    from scipy.linalg import expm
    from scipy.optimize import linprog

    from .feasibility import a_y_limit
    from .roads import Clothoid, Line, Road, Start

    corners = _corners(vehicle)
    v = float(check_speed(v_x, "v_x", single=True))
    if isinstance(margin, bool) or not isinstance(margin, int | float) or \
            not (math.isfinite(margin) and 0.0 <= margin <= 0.2):
        raise OperatingPointError(f"margin must be finite and between 0 and 0.2 m, got "
                                  f"{margin!r}", argument="margin")
    plant = vehicle if plant is None else plant
    width = vehicle.width
    front, rear = corners[0][1], corners[2][1]
    gates = iso3888_2_gates(width)
    # the inverse law on eq. (1.14): delta = (a_y - C x) / D, x' = A x + B delta
    a_mat, b_vec = state_matrices(vehicle.params, v)
    c_vec = a_mat[0] + np.array([0.0, v])
    d = float(b_vec[0])
    a_inv, b_inv = a_mat - np.outer(b_vec, c_vec) / d, b_vec / d
    knots = _APPROACH + np.arange(-_BEST_BEFORE, gates[2][1] + _BEST_AFTER + 1e-9,
                                  _BEST_KNOT_SPACING)
    s = np.arange(0.0, knots[-1] + _BEST_STEP / 2, _BEST_STEP)
    n_s, n_k = s.size, knots.size - 2  # the first and last knot: zero curvature
    phi = np.stack([np.interp(s, knots, np.eye(n_k + 2)[j + 1]) for j in range(n_k)], axis=1)

    def integral(m):
        out = np.zeros_like(m)
        out[1:] = np.cumsum(0.5 * (m[1:] + m[:-1]) * _BEST_STEP, axis=0)
        return out

    theta = integral(phi)  # heading per unit knot curvature
    step = _BEST_STEP / v
    a_d = expm(a_inv * step)
    b_d = np.linalg.solve(a_inv, a_d - np.eye(2)) @ b_inv
    a_y = v**2 * phi
    states = np.zeros((n_s, 2, n_k))
    for k in range(1, n_s):  # the inverse run, the input held at each step's mean
        states[k] = a_d @ states[k - 1] + np.outer(b_d, 0.5 * (a_y[k] + a_y[k - 1]))
    slope = np.gradient(phi, _BEST_STEP, axis=0)
    rate = (-(c_vec / d) @ np.einsum("ij,kjn->kin", a_inv, states)
            - float((c_vec / d) @ b_inv) * a_y + v**3 * slope / d)
    psi = theta - states[:, 0, :] / v
    rate_max = DELTA_RATE_MAX
    own = plant.actuator.delta_rate_max
    if own is not None and math.isfinite(own):
        rate_max = min(rate_max, float(own))
    a_max = a_y_limit(plant, v)[0] if plant.tire.model != "linear" else math.inf
    n_v = n_k + 2  # y0, the knot curvatures, the use
    uses = []
    for use in (rate[::2] / rate_max, v**2 * np.eye(n_k) / a_max):
        row = np.column_stack([np.zeros(len(use)), use, -np.ones(len(use))])
        uses += [row, np.column_stack([row[:, :1], -row[:, 1:-1], row[:, -1:]])]
    cost = np.zeros(n_v)
    cost[-1] = 1.0
    index = np.arange(n_s, dtype=float)
    theta_1 = psi_1 = np.zeros(n_s)  # the first pass in small angles
    for _ in range(_BEST_PASSES):
        # y and the footprint linearised about the last pass's heading and yaw
        cos_1, sin_1 = np.cos(theta_1), np.sin(theta_1)
        lateral = integral(cos_1[:, None] * theta)
        lateral_0 = integral((sin_1 - cos_1 * theta_1)[:, None])[:, 0]
        x_path = -_APPROACH + integral(cos_1[:, None])[:, 0]
        cp, sp = np.cos(psi_1), np.sin(psi_1)
        rows, bounds = [], []
        for f in (rear, 0.5 * (rear + front), front):
            for left in (width / 2, -width / 2):
                gain = (f * cp - left * sp)[:, None]
                fixed = lateral_0 + f * (sp - cp * psi_1) + left * (cp + sp * psi_1)
                x_body = x_path + f * cp - left * sp
                for x0, x1, lo, hi in gates:
                    w = np.interp(np.linspace(x0, x1, _BEST_STATIONS), x_body, index)
                    i = np.minimum(w.astype(int), n_s - 2)
                    u = w - i
                    y = ((1 - u)[:, None] * (lateral[i] + gain[i] * psi[i])
                         + u[:, None] * (lateral[i + 1] + gain[i + 1] * psi[i + 1]))
                    y_fixed = (1 - u) * fixed[i] + u * fixed[i + 1]
                    row = np.column_stack([np.ones(w.size), y, np.zeros(w.size)])
                    rows += [row, -row]
                    bounds += [hi - margin - y_fixed, y_fixed - lo - margin]
        lp = linprog(cost, A_ub=np.vstack(rows + uses),
                     b_ub=np.concatenate(bounds + [np.zeros(len(r)) for r in uses]),
                     A_eq=np.concatenate([[0.0], theta[-1], [0.0]])[None, :], b_eq=[0.0],
                     bounds=[(None, None)] * (n_v - 1) + [(0.0, None)], method="highs")
        if lp.status != 0:
            return None, math.nan
        theta_1, psi_1 = theta @ lp.x[1:-1], psi @ lp.x[1:-1]
    kappa = np.concatenate([[0.0], lp.x[1:-1], [0.0]])
    segments = [Line(float(knots[0]))]
    segments += [Clothoid(float(b - a), float(ka), float(kb)) for a, b, ka, kb in
                 zip(knots[:-1], knots[1:], kappa[:-1], kappa[1:], strict=True)]
    segments.append(Line(_EXIT + _BEST_AFTER))
    road = Road(tuple(segments), Start(-_APPROACH, float(lp.x[0]), 0.0),
                name="iso3888-2 best line")
    return road, float(lp.x[-1])


def _corners(vehicle: Vehicle):
    """Body coordinates of the footprint's corners [m]: (name, forward, left)."""
    w = vehicle.require("width", "iso3888-2")
    front = vehicle.a1 + vehicle.require("front_overhang", "iso3888-2")
    rear = -(vehicle.a2 + vehicle.require("rear_overhang", "iso3888-2"))
    return (("front left", front, w / 2), ("front right", front, -w / 2),
            ("rear left", rear, w / 2), ("rear right", rear, -w / 2))


def _clearance(vehicle, gates, response):
    """The smallest clearance of the footprint to a gate's edge over the run.

    The footprint is a rectangle; against a gate's straight edges its nearest points
    are its corners inside the gate and the points where its sides cross the gate's
    entry and exit lines (the first and last cones). Returns (clearance [m], time [s],
    x [m], where, section number 1, 3 or 5); a negative clearance is outside the gate (a cone
    hit). The footprint between the gates is free; a run whose state is not finite
    counts as outside.
    """
    t = response.time
    big_x, big_y, psi = (np.asarray(response.outputs[k], dtype=float) for k in ("X", "Y", "psi"))
    if not (np.all(np.isfinite(big_x)) and np.all(np.isfinite(big_y))):
        k = int(np.argmin(np.isfinite(big_x) & np.isfinite(big_y)))
        return (-math.inf, float(t[k]), math.nan, "the whole car (the run diverged)", 0)
    c, s_ = np.cos(psi), np.sin(psi)
    corners = [(name, big_x + fwd * c - left * s_, big_y + fwd * s_ + left * c)
               for name, fwd, left in _corners(vehicle)]
    sides = ((0, 1, "front"), (2, 3, "rear"), (0, 2, "left side"), (1, 3, "right side"))
    best = (math.inf, math.nan, math.nan, "", 0)

    def keep(margin, inside, xs, name, n):
        nonlocal best
        margin = np.where(inside, margin, math.inf)
        k = int(np.argmin(margin))
        if margin[k] < best[0]:
            best = (float(margin[k]), float(t[k]), float(xs[k]), name, n)

    for n, (x0, x1, lo, hi) in zip((1, 3, 5), gates, strict=True):
        for name, xc, yc in corners:
            keep(np.minimum(yc - lo, hi - yc), (xc >= x0) & (xc <= x1), xc, f"{name} corner", n)
        for i, j, side in sides:
            (_, xa, ya), (_, xb, yb) = corners[i], corners[j]
            for edge in (x0, x1):
                span = (np.minimum(xa, xb) <= edge) & (np.maximum(xa, xb) >= edge) & (xa != xb)
                u = np.where(span, (edge - xa) / np.where(xa != xb, xb - xa, 1.0), 0.0)
                y = ya + u * (yb - ya)
                keep(np.minimum(y - lo, hi - y), span, np.full(t.size, edge),
                     f"{side} at the section's {'entry' if edge == x0 else 'exit'} cone", n)
    return best


def obstacle_avoidance(vehicle: Vehicle, v_x: float = ISO7401_SPEED, *, law: str = "inverse",
                       feedback: str | None = "lqr", plant: Vehicle | None = None,
                       path: str = "best", margin: float = BEST_LINE_MARGIN,
                       find_max_speed: bool = True, speed_range=(5.0, 40.0),
                       tolerance: float = 0.1, dt: float = DT) -> ProvingGroundResult:
    r"""ISO 3888-2 obstacle avoidance (severe double lane change): the footprint through the gates.

    As we read ISO 3888-2:2011 (Table 1, Figure 1): five sections of 12,
    13.5, 11, 12.5 and 12 m (61 m); section 1 is :math:`1.1W + 0.25` m wide,
    section 3 :math:`W + 1` m, 1 m to the left of section 1's left edge,
    section 5 3 m, aligned with section 1's right edge, for the vehicle's
    width :math:`W`; sections 2 and 4 have no cones
    (:data:`ISO3888_2_SECTIONS`, :func:`iso3888_2_gates`; cross-checked with
    Project Chrono's ISO 3888-2 track). The track limits are taken as the
    straight lines through the cones' bases (the standard's cones are
    tangent to them). The standard's driver releases the throttle at
    section 1; the model keeps the entry speed ``v_x``.

    The driver is a law of :func:`lazyveh_ctrl.follow_road` (feed-forward
    ``law`` and ``feedback``, with the vehicle's actuator and the steer
    limits it enforces) on a path laid through the gates: by default the
    best line for the car at the entry speed (:func:`iso3888_2_best_road`:
    the one that asks the least steer rate, and on a saturating tire the
    least lateral acceleration), so that the verdict is the car's and not
    the path's; or (``path='s-curves'``) lines along each coned section's
    centre joined across the gaps by clothoid S-curves
    (:func:`iso3888_2_road`); a 20 m straight before and after. The run
    passes when no corner of the
    footprint (:math:`a_1` plus the front overhang ahead of the mass
    centre, :math:`a_2` plus the rear overhang behind, :math:`\pm W/2`)
    leaves a gate while it is in it; the clearance is the smallest distance
    of a corner to a gate edge (negative: outside).

    Parameters
    ----------
    vehicle : Vehicle
        The car: its ``width``, ``front_overhang`` and ``rear_overhang`` are
        needed (optional TOML keys); the controller's model.
    v_x : float
        Entry speed [m/s]; default 80 km/h.
    law, feedback : str
        As :func:`lazyveh_ctrl.follow_road` (default inverse + LQR).
    plant : Vehicle, optional
        The simulated car (a saturating tire, another car); default
        ``vehicle``. Its footprint is ``vehicle``'s.
    path : {'best', 's-curves'}
        The path driven (:data:`ISO3888_2_PATHS`); the best line is designed
        anew for every speed run.
    margin : float
        The best line's clearance from the gate edges [m], in [0, 0.2].
    find_max_speed : bool
        Also find the highest entry speed that passes, by bisection on
        ``speed_range`` to ``tolerance`` (as :func:`lazyveh_ctrl.failure_level`
        does: passing is assumed to hold below a passing speed).
    speed_range : (float, float)
        Lowest and highest entry speed of the bisection [m/s].
    tolerance : float
        Bisection width [m/s].
    dt : float
        Output step [s], in (0, 0.05] (0.22 m of travel at 80 km/h and 0.01 s).

    Returns
    -------
    ProvingGroundResult
        Metrics ``clearance`` [m] (smallest, negative when a cone is hit),
        ``clearance_time`` [s], ``clearance_x`` [m] (along the track from
        section 1's entry), ``clearance_section`` (1, 3 or 5),
        the gates' ``gate_width_1``, ``gate_width_3``, ``gate_width_5`` [m],
        ``time_at_steer_rate_limit`` [s] (how long the run's steer was on
        its rate limit), ``path_use`` [1] (the best line's peak use of the
        car, :func:`iso3888_2_best_road`; nan on the S-curves) and, with
        ``find_max_speed``, ``max_passing_speed`` [m/s] (nan if the lowest
        speed fails). Verdict: the clearance at least 0 m ("ISO 3888-2
        4.1"). ``notes`` names the corner of the smallest clearance, and what
        bounds the highest passing speed.

    Raises
    ------
    VehicleParameterError
        The vehicle has no ``width``, ``front_overhang`` or ``rear_overhang``
        (the message names the TOML key).
    OperatingPointError
        A bad speed, speed range, tolerance, margin or dt.
    OptionError
        A ``path`` not in :data:`ISO3888_2_PATHS`.
    """
    from .follow import follow_road

    test, standard = "iso3888-2", "ISO 3888-2:2011 obstacle avoidance, Table 1 (as we read it)"
    width = vehicle.require("width", "iso3888-2")
    _corners(vehicle)  # the overhangs, before anything runs
    v = float(check_speed(v_x, "v_x", single=True))
    step = _check_range("dt", dt, "s", 0.05)
    tol = _check_range("tolerance", tolerance, "m/s", 10.0)
    lo, hi = (float(check_speed(x, "speed_range", single=True)) for x in speed_range)
    if not lo < hi:
        raise OperatingPointError(f"speed_range must be (low, high) with low < high m/s, got "
                                  f"{tuple(speed_range)!r}", argument="speed_range")
    check_option("path", path, ISO3888_2_PATHS)
    if path == "best":
        iso3888_2_best_road(vehicle, v, margin=margin, plant=plant)  # the margin, at once
    gates = iso3888_2_gates(width)
    fixed = iso3888_2_road(width)
    cond = {"v_x": v, "width": width, "law": law, "feedback": str(feedback), "path": path}
    notes = []

    def drive(speed):
        road, use = fixed, math.nan
        if path == "best":
            road, use = iso3888_2_best_road(vehicle, speed, margin=margin, plant=plant)
            if road is None:
                return None, f"no line keeps {margin:g} m from the gate edges", use
        try:
            res = follow_road(vehicle, road, speed, law=law, feedback=feedback, plant=plant,
                              check=False, dt=step)
        except (DivergenceError, CriticalSpeedError, NoSteadyStateError) as exc:
            return None, f"{exc}", use
        return res, _clearance(vehicle, gates, res.response), use

    res, found, use = drive(v)
    if res is None:
        return _not_completed(test, standard, vehicle, cond, f"the run at {v:.6g} m/s: {found}")
    clearance, t_min, x_min, corner, gate = found
    metrics = {}

    def add(name, value, unit, words):
        metrics[name] = Metric(name, float(value), unit, words)

    add("clearance", clearance, "m", "smallest distance of a footprint corner to a gate edge "
        "(negative: outside)")
    add("clearance_time", t_min, "s", "when")
    add("clearance_x", x_min, "m", "where, along the track from section 1's entry")
    add("clearance_section", gate, "1", "in which coned section (1, 3 or 5)")
    for n, g in zip((1, 3, 5), gates, strict=True):
        add(f"gate_width_{n}", g[3] - g[2], "m", f"the width of section {n} (Table 1)")
    add("time_at_steer_rate_limit", res.time_at_delta_rate_max, "s",
        "time the steer was on its rate limit")
    add("path_use", use, "1", "the best line's peak use of the car (steer rate, tire)")
    notes.append(f"smallest clearance {clearance:.3g} m: the {corner} at x = {x_min:.4g} m, "
                 f"section {gate}")
    if find_max_speed:
        failed = {}

        def passes(speed):
            run, got, use_at = drive(speed)
            ok = not isinstance(got, str) and got[0] >= 0.0
            if not ok:
                failed[speed] = (run, use_at)
            return ok

        if not passes(lo):
            top = math.nan
            notes.append(f"fails already at the lowest entry speed {lo:g} m/s")
        elif passes(hi):
            top = hi
            notes.append(f"passes up to the highest entry speed tried, {hi:g} m/s")
        else:
            while hi - lo > tol:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if passes(mid) else (lo, mid)
            top = lo
            run, use_at = failed[hi]
            why = (f"its steer is on the rate limit for {run.time_at_delta_rate_max:.3g} s"
                   if run is not None and run.time_at_delta_rate_max > 0 else
                   "it never reaches the steer-rate limit")
            if math.isfinite(use_at):
                why += f"; the best line asks {use_at:.3g} of the car"
            notes.append(f"fails from {hi:.4g} m/s: {why}")
        add("max_passing_speed", top, "m/s", f"highest entry speed that passes (bisection to "
            f"{tol:g} m/s)")
    verdict = Verdict("clearance", clearance, 0.0, "m", "min", bool(clearance >= 0.0),
                      "ISO 3888-2 4.1", f"{corner}, section {gate}")
    curves = []
    t = res.time
    big_x, big_y, psi = (np.asarray(res.response.outputs[k]) for k in ("X", "Y", "psi"))
    line = res.road.position(np.linspace(0.0, res.road.length, 801))
    curves.append(Curve("track", f"path ({path})", np.asarray(line[0]), np.asarray(line[1]),
                        "x [m]", "y [m]", "--"))
    curves.append(Curve("track", "mass centre", big_x, big_y, "x [m]", "y [m]"))
    for name, fwd, left in _corners(vehicle):
        curves.append(Curve("track", name, big_x + fwd * np.cos(psi) - left * np.sin(psi),
                            big_y + fwd * np.sin(psi) + left * np.cos(psi), "x [m]", "y [m]",
                            ":"))
    for n, (x0, x1, y_lo, y_hi) in zip((1, 3, 5), gates, strict=True):
        for label, edge in (("cones" if n == 1 else "_cones", y_lo), ("_cones", y_hi)):
            curves.append(Curve("track", label, np.array([x0, x1]), np.array([edge, edge]),
                                "x [m]", "y [m]", "k-"))
    curves.append(Curve("steer", "delta", t, np.degrees(res.delta), "t [s]", "delta [deg]"))
    return ProvingGroundResult(test=test, standard=standard, vehicle=vehicle, conditions=cond,
                               metrics=metrics, verdicts=(verdict,), response=res.response,
                               curves=tuple(curves), notes=tuple(notes))


#: The tests of :func:`run_test`, by name (the CLI's ``lazyveh-ctrl test NAME``), in the
#: order of :data:`lazyveh_ctrl.core.conventions.PROVING_GROUND_TESTS`.
TESTS = dict(zip(PROVING_GROUND_TESTS, (step_steer, frequency_response, steady_state_circle,
                                        obstacle_avoidance, sine_with_dwell), strict=True))


#: The optional vehicle dimensions each test needs (:meth:`Vehicle.require`).
NEEDS = {"iso3888-2": ("width", "front_overhang", "rear_overhang")}


def missing(name: str, vehicle: Vehicle) -> tuple:
    """The dimensions test ``name`` needs that ``vehicle`` lacks (empty: it can run).

    ``lazyveh-ctrl test all`` and the report's sheet skip such a test, saying so.
    """
    return tuple(k for k in NEEDS.get(name, ()) if getattr(vehicle, k) is None)


def run_test(name: str, vehicle: Vehicle, **options) -> ProvingGroundResult:
    """Run the test ``name`` (a key of :data:`TESTS`) with its options.

    Raises
    ------
    OptionError
        An unknown test name.
    """
    check_option("test", name, tuple(TESTS))
    return TESTS[name](vehicle, **options)

