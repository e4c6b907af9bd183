r"""Fast simulation kernel of the path-augmented bicycle model, eq. (1.55).

Pure numpy/scipy. The five states are ``(v_y, r, X, Y, psi)``; the inputs
``v_x(t)`` [m/s] and ``delta(t)`` [rad] are piecewise linear between the
samples given at ``timepts``, as in python-control's ``input_output_response``.

Method
------
The sub-system ``(v_y, r, psi)`` of eqs. (1.14), (1.54) is linear in the state
and does not depend on ``X, Y``. On each step we append ``delta`` and its
(constant) slope to the state, which makes the step generator homogeneous,

.. math::

    \dot w = L(v_x(t))\, w,\qquad
    w = (v_y, r, \psi, \delta, \dot\delta),

and propagate it with the sixth-order Magnus integrator of Blanes, Casas and
Ros (three Gauss-Legendre nodes) and a matrix exponential. ``L`` depends on
time only through ``v_x``, so at constant ``v_x`` the commutator terms vanish
identically and the step is the exact first-order-hold discretisation. Step
exponentials are computed once per distinct ``(v_x start, v_x end, step)``
and vehicle, vectorised, from Taylor series of the 2x2 block (the rest of the
exponential follows from the block structure). At a varying speed the
generator and its exponential are written on the blocks, componentwise over
steps and vehicles (:math:`A(v) = P/v - v E`; :math:`\varphi_j` of the 2x2
block by Cayley-Hamilton), so that a batch costs arithmetic, not calls.

*Constant* ``v_x`` *per vehicle on a uniform grid*: every step has the same
map, :math:`x_{k+1} = \Phi x_k + G g_k` with :math:`g_k = (\delta_k,
\dot\delta_k)`. For one trace (and each of up to eight, one by one, so that
a small batch gives each trace as alone, bit for bit) the recursion over
``(v_y, r)`` is one unit lower-triangular banded system (LAPACK ``dtbtrs``,
forward substitution) and ``psi`` a running sum. A batch (the usual case)
runs it as a blocked scan: within blocks of :math:`B \le 16` steps (32 for a few traces)

.. math::

    x_{bB+i} = \Phi^i \Bigl(s_b + \sum_{j<i} \Phi^{-j-1} G\, g_{bB+j}\Bigr),

where the sums of all blocks (and, for a shared steer input, all vehicles)
are one matrix product with the inputs, and the block starts :math:`s_b`
follow from a short recursion over the blocks. :math:`B` is the longest block
with :math:`\|\Phi^B\|\,\|\Phi^{-B}\| \le 10^3`, which bounds the
amplification of rounding; no eigen-decomposition is used, so oscillatory,
overdamped and repeated-eigenvalue vehicles are one case. If already one step
exceeds the bound (very stiff steps), the general recursion below is used.

*Otherwise* (``v_x`` ramps, non-uniform grids) the recursion over steps is a
unit lower-triangular banded linear system, solved by LAPACK ``dtbtrs`` for a
few traces, and a loop over time vectorised over the batch for many, whose
step maps are made a block of steps at a time just before it needs them.

The positions ``X, Y`` (eqs. 1.52-1.53) are integrated with the two-point
Hermite (corrected trapezoidal) quadrature of order 4, whose end-point
derivatives follow exactly from the ODE; at constant ``v_x`` and a uniform
step its sums telescope to one cumulative sum of :math:`\dot X + i \dot Y`
and an end-point term. Where the speed varies they take the two-point Hermite
quadrature of order 6 (first and second derivatives from the ODE,
:func:`_positions_lpv6`), whose smaller error lets the internal steps be the
samples themselves up to a twice larger stiffness bound on the intervals of
constant speed (:data:`MAX_STIFF_STEP_LPV`; the Magnus steps where the speed
changes keep theirs): on the chapter's speed ramp 1e-11 m from DOP853 instead
of 2e-10 to 7e-9 m, and on 933 points instead of 1133 for a batch whose
stiffest car needs substeps at 10 m/s. Batches run in vehicle-major chunks on
all cores.
"""

from __future__ import annotations

import math
import os
import queue
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.linalg import expm, lapack

from lazyveh_ctrl.core.accel import check_kernel
from lazyveh_ctrl.core.conventions import PARAM_NAMES
from lazyveh_ctrl.core.model import base_coefficients, speed_coefficients, state_matrices
from lazyveh_ctrl.errors import (
    DivergenceError,
    ManeuverError,
    OperatingPointError,
    VehicleParameterError,
)

__all__ = [
    "DIVERGENCE_BOUND",
    "MAX_INTERNAL_STEPS",
    "TIGHT_SOLVE_IVP",
    "check_internal_steps",
    "decay_rate_bound",
    "divergence_error",
    "diverged",
    "input_kinks",
    "rk4",
    "simulate_path",
    "solve_ivp_options",
    "solve_ivp_pieces",
    "STIFF_RATIO",
]

#: Bound on the magnitudes of v_y [m/s] and r [rad/s]: a run that passes it has diverged
#: (above the critical speed the lateral plant is unstable) and raises
#: DivergenceError; every engine (linear or nonlinear) stops there.
DIVERGENCE_BOUND = 1e3


#: Default ``solve_ivp`` options of the ``'scipy'`` and ``'control'`` engines: DOP853
#: at rtol 1e-11 leaves ~3e-8 in v_y over a steer ramp; these (with restarts at the
#: input kinks) agree with the fast engine to ~1e-12 on the linear model.
TIGHT_SOLVE_IVP = {"rtol": 1e-12, "atol": 1e-13, "max_step": 0.05}
#: Largest ``step * rate`` (the longest step ``solve_ivp`` may take, its ``max_step`` or the
#: run, against the fastest decay rate of the car's lateral modes, :func:`decay_rate_bound`)
#: for an explicit method: beyond it the method's steps are bound by its stability (about
#: 6 / rate for DOP853), not by the accuracy asked for, and a tiny, very stiff car takes
#: minutes. Such a run is stiff: the default method becomes LSODA (it switches to its
#: implicit BDF where the run is stiff).
STIFF_RATIO = 100.0
#: The explicit methods of :func:`scipy.integrate.solve_ivp`.
_EXPLICIT = ("RK23", "RK45", "DOP853")


def solve_ivp_options(solve_ivp_kwargs, params, v_x, duration: float) -> tuple[str, dict]:
    """The ``solve_ivp`` method and options of a run: a stiff method for a stiff car.

    The one rule of the ``'scipy'`` and ``'control'`` engines, linear and
    saturating: a run is stiff when the longest step times the fastest decay
    rate of the car's lateral modes (:func:`decay_rate_bound` at its lowest
    speed; a saturating tire's slope is at most its cornering stiffness) passes
    :data:`STIFF_RATIO`. Then the default method is ``'LSODA'`` (its implicit
    BDF where the run is stiff; on a tiny, very stiff car it agrees with the
    fast engine's exact discretisation to 1e-13 in :math:`v_y`), and an
    explicit method asked for is refused with the reason instead of grinding
    for minutes.

    Parameters
    ----------
    solve_ivp_kwargs : dict or None
        The caller's options (default :data:`TIGHT_SOLVE_IVP`, method DOP853).
    params : array_like, shape (6,) or (n, 6)
        The car(s).
    v_x : array_like
        The speeds of the run [m/s], > 0.
    duration : float
        The run's length [s].

    Returns
    -------
    method : str
    kwargs : dict
        The other options.

    Raises
    ------
    OptionError
        An explicit method asked for on a stiff run (the message names the
        rate, the step and their ratio).
    """
    from lazyveh_ctrl.errors import OptionError

    kwargs = dict(TIGHT_SOLVE_IVP) if solve_ivp_kwargs is None else dict(solve_ivp_kwargs)
    method = kwargs.pop("method", None)
    rate = float(np.max(decay_rate_bound(params, float(np.min(v_x)))))
    step = min(float(kwargs.get("max_step", math.inf)), float(duration))
    ratio = rate * step
    stiff = not ratio <= STIFF_RATIO
    if method is None:
        return ("LSODA" if stiff else "DOP853"), kwargs
    if stiff and method in _EXPLICIT:
        raise OptionError(
            f"solve_ivp_kwargs: method {method!r} is explicit and the run is stiff: the car's "
            f"lateral modes decay at up to {rate:.3g} 1/s against steps of up to {step:.3g} s "
            f"(ratio {ratio:.3g}, above {STIFF_RATIO:g}), so its steps would be bound by "
            "stability, not accuracy; use method='LSODA' (the default for such a run), "
            "'Radau' or 'BDF'",
            argument="solve_ivp_kwargs")
    return method, kwargs


def diverged(time, x, *args):
    """Terminal event of ``solve_ivp``: zero where abs(v_y) or abs(r) reaches the bound."""
    return DIVERGENCE_BOUND - max(abs(x[0]), abs(x[1]))


diverged.terminal = True


def divergence_error(label: str, t: float, states, cause: str | None = None, *,
                     kind: type = DivergenceError) -> DivergenceError:
    """The error of a run that passed :data:`DIVERGENCE_BOUND` at time ``t`` [s].

    ``states`` holds ``(v_y, r)`` there; the message names the larger, and
    ``cause`` (why it grew, :func:`lazyveh_ctrl.plant.divergence_cause`) when
    the caller knows it. The error keeps ``label``, ``time``, ``states``,
    ``signal``, ``bound``, ``unit`` and ``cause``, so that a caller who knows
    the car can add the cause; ``kind`` is its class
    (:class:`~lazyveh_ctrl.errors.InputDivergenceError` for a stable car,
    :func:`lazyveh_ctrl.plant.explain_divergence`).
    """
    name = "v_y" if abs(states[0]) >= abs(states[1]) else "r"
    unit = "m/s" if name == "v_y" else "rad/s"
    error = kind(
        f"{label}: {name} passed {DIVERGENCE_BOUND:g} {unit} at t = {t:.6g} s"
        + (f"; {cause}" if cause else ""))
    error.label, error.time, error.states = label, float(t), (float(states[0]),
                                                              float(states[1]))
    error.signal, error.bound, error.unit = name, float(DIVERGENCE_BOUND), unit
    error.cause = cause or ""
    return error


def input_kinks(t, *signals) -> np.ndarray:
    """Indices of the samples where piecewise-linear signals change slope, and the ends.

    An integrator restarted there sees smooth inputs on every piece. A slope
    change counts when it passes both 1e-12 of the signal's largest slope
    and what rounding of the samples makes of a straight line: a value
    rounded to its last bit moves the slope by ``eps |y| / dt``, which on a
    slow ramp (0.042 rad over 142 s) passed the first bound at every sample
    and cut the run into one piece per sample.
    """
    idx = {0, t.size - 1}
    dt = np.diff(t)
    for y in signals:
        slope = np.diff(y) / dt
        scale = max(float(np.max(np.abs(slope))), 1e-300)
        rounding = 64.0 * np.finfo(float).eps * float(np.max(np.abs(y))) / float(np.min(dt))
        bound = max(1e-12 * scale, rounding)
        idx.update((np.nonzero(np.abs(np.diff(slope)) > bound)[0] + 1).tolist())
    return np.array(sorted(idx))


def solve_ivp_pieces(fun, t, cuts, x0, piece_args, *, on_event, method="DOP853",
                     events=diverged, **kwargs) -> np.ndarray:
    r""":func:`scipy.integrate.solve_ivp` restarted at every cut: the states at ``t``.

    The one piecewise integrator of the ``'scipy'`` engines (the linear and
    the nonlinear path model): inputs that are linear between samples have
    kinks, and an integrator restarted there sees smooth inputs on every
    piece (:func:`input_kinks`).

    Parameters
    ----------
    fun : callable
        ``fun(time, x, *args)``, the right-hand side.
    t : ndarray, shape (n_t,)
        Output times [s].
    cuts : ndarray of int
        Indices into ``t`` of the piece ends, increasing, from 0 to
        ``n_t - 1`` (:func:`input_kinks`).
    x0 : array_like, shape (n,)
        State at ``t[0]``.
    piece_args : callable
        ``piece_args(a, b)``: the ``args`` of ``fun`` on the piece from
        ``t[a]`` to ``t[b]``.
    on_event : callable
        ``on_event(time, x)``: the exception to raise when the terminal
        event stops a piece (a divergence), from its time and state.
    method : str
        The ``solve_ivp`` method (default DOP853).
    events : callable
        Terminal event (default :func:`diverged`).
    **kwargs
        Further ``solve_ivp`` options (``rtol``, ``atol``, ``max_step``).

    Returns
    -------
    ndarray, shape (n, n_t)
        States at ``t``; each piece starts from the end of the one before.

    Raises
    ------
    RuntimeError
        ``solve_ivp`` failed.
    """
    from scipy.integrate import solve_ivp

    x = np.asarray(x0, dtype=float)
    out = np.empty((x.size, t.size))
    out[:, 0] = x
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        sl = slice(a, b + 1)
        sol = solve_ivp(fun, (t[a], t[b]), x, method=method, t_eval=t[sl],
                        args=piece_args(a, b), events=events, **kwargs)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        if sol.status == 1:  # the terminal event ended the piece
            raise on_event(float(sol.t_events[0][0]), sol.y_events[0][0])
        out[:, sl] = sol.y
        x = sol.y[:, -1]
    return out


def rk4(rhs, x, steps, on_sample, *, stage, advance, substeps: int = 1):
    r"""The classical fourth-order Runge-Kutta method on a fixed grid: the one RK4.

    Every fixed-step integration of the package runs this scheme (the
    closed-loop kernel and the LPV response of
    :mod:`lazyveh_ctrl.core.closedloop`); what differs is the state's
    representation (Python floats, or numpy rows written in place), given by
    ``stage`` and ``advance``.

    Parameters
    ----------
    rhs : callable
        ``rhs(x, j, slot) -> (dx, extra)``: the derivative at stage ``j`` of
        the stage grid (step ``i`` reads ``2 i``, ``2 i + 1`` twice and
        ``2 i + 2``, :func:`lazyveh_ctrl.core.closedloop.stage_times`);
        ``slot`` (0 to 3) names the stage, for a buffer of its own;
        ``extra`` (e.g. the steer) goes to ``on_sample``.
    x : object
        The initial state, in the representation of ``stage``.
    steps : sequence of float
        Step lengths [s].
    on_sample : callable
        ``on_sample(n, x, extra)`` at the start and after every
        ``substeps`` steps (output sample ``n``).
    stage : callable
        ``stage(x, k, c)``: :math:`x + c\,k`.
    advance : callable
        ``advance(x, k1, k2, k3, k4, h6)``: :math:`x + h_6\,((k_2 + k_3)
        \cdot 2 + k_1 + k_4)`, in that order of operations.
    substeps : int
        Steps per output sample.

    Returns
    -------
    object
        The final state.

    Notes
    -----
    .. math::

        k_1 = f(t_i, x_i),\quad k_2 = f(t_i + \tfrac h2, x_i + \tfrac h2 k_1),\quad
        k_3 = f(t_i + \tfrac h2, x_i + \tfrac h2 k_2),\quad
        k_4 = f(t_i + h, x_i + h k_3),

        x_{i+1} = x_i + \tfrac h6 (k_1 + 2 k_2 + 2 k_3 + k_4);

    the first stage of a step is the last derivative of the one before.
    """
    k1, extra = rhs(x, 0, 0)
    on_sample(0, x, extra)
    for i, h in enumerate(steps):
        j = 2 * i
        hh = 0.5 * h
        k2, _ = rhs(stage(x, k1, hh), j + 1, 1)
        k3, _ = rhs(stage(x, k2, hh), j + 1, 2)
        k4, _ = rhs(stage(x, k3, h), j + 2, 3)
        x = advance(x, k1, k2, k3, k4, h / 6.0)
        k1, extra = rhs(x, j + 2, 0)
        if (i + 1) % substeps == 0:
            on_sample((i + 1) // substeps, x, extra)
    return x


#: Largest internal step [s] used when ``substeps`` is None.
MAX_STEP = 0.01
#: Largest ``h (|A_11| + |A_22|)`` used when ``substeps`` is None (stiffness bound).
MAX_STIFF_STEP = 0.25
#: The same bound on the intervals of constant speed of a run whose speed varies: there
#: ``X, Y`` take the order-6 quadrature (:func:`_positions_lpv6`), whose error bound for
#: a mode of rate lambda, ``(h lambda)^6 / 100800``, is at 0.5 still 35x below the
#: order-4 one at :data:`MAX_STIFF_STEP`, ``(h lambda)^4 / 720``, and the step maps are
#: exact. Where the speed changes the sixth-order Magnus steps keep
#: :data:`MAX_STIFF_STEP` (:func:`_stiff_bounds`).
MAX_STIFF_STEP_LPV = 0.5
#: Most internal steps of one trace: a stiffer car (or a finer grid) is refused.
MAX_INTERNAL_STEPS = 10**7
#: Grid points per batch chunk of the recursion (24 bytes each) and of the quadrature.
_CHUNK_POINTS = 1 << 23
_QUAD_POINTS = 1 << 18
#: Grid points per batch chunk of the blocked scan.
_SCAN_POINTS = 1 << 17
#: Largest ``|Phi^B| |Phi^-B|`` of a scan block (rounding amplification) and block length.
_SCAN_GROWTH = 1e3
#: Longest scan block for many traces and for fewer than ``_SCAN_FEW``: the block
#: sums cost ~12 B flops a point, the recursion over the blocks n_f / B numpy steps.
_SCAN_MAX_BLOCK = 16
_SCAN_MAX_BLOCK_FEW = 32
_SCAN_FEW = 32
#: At most this many traces at constant v_x on a uniform grid run one by one
#: (:func:`_simulate_one`, each as alone bit for bit); more take the blocked scan.
_ONE_BY_ONE = 8
#: Largest ``m n k`` of one matrix product in the worker threads (OpenBLAS runs
#: smaller products on one thread).
_GEMM_SIZE = 1 << 18
#: Step lengths equal to this many seconds are treated as one (float noise of grids).
_STEP_QUANTUM = 1e-13

#: Fewer traces than this (a chunk) take the banded solve of the step recursion
#: (:func:`_recursion_banded`: a few calls per run, the maps of all steps in memory), more
#: the loop over time (:func:`_recursion_blocks`: a few calls per step, numpy over the
#: batch); the two cost the same near 300 traces of the chapter speed ramp.
_FEW_TRACES = 256
#: Most trace-steps of the banded solve (its maps: 15 doubles each, 31 MB at the most).
_BANDED_POINTS = 1 << 18
#: Step-map entries per block of :func:`_recursion_blocks` (8 bytes each).
_BLOCK_POINTS = 1 << 21

_GAUSS3 = 0.5 + np.array([-1.0, 0.0, 1.0]) * np.sqrt(15.0) / 10.0


def _as_batch(name, value, width, unit):
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ManeuverError(
            f"{name} must have shape ({width},) or (n_batch, {width}), got {np.shape(value)}"
        )
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)][0]
        raise ManeuverError(f"{name} must be finite [{unit}], got {bad}")
    return arr


def _validate(params, timepts, v_x, delta, x0):
    t = np.asarray(timepts, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ManeuverError(f"timepts must be 1-D with >= 2 points [s], got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ManeuverError(f"timepts must be finite [s], got {t[~np.isfinite(t)][0]}")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        raise ManeuverError(
            f"timepts must be strictly increasing [s], got {t[k]} then {t[k + 1]}"
        )
    p = np.asarray(params, dtype=float)
    p = p[None, :] if p.ndim == 1 else p
    if p.ndim != 2 or p.shape[1] != len(PARAM_NAMES):
        raise VehicleParameterError(
            f"params must have shape (6,) or (n_batch, 6) in the order {PARAM_NAMES}, "
            f"got {np.shape(params)}"
        )
    bad = ~(np.isfinite(p) & (p > 0))
    if np.any(bad):
        i, j = np.argwhere(bad)[0]
        raise VehicleParameterError(
            f"params[..., {j}] ({PARAM_NAMES[j]}) must be finite and > 0 (SI), got {p[i, j]}"
        )
    vx = _as_batch("v_x", v_x, t.size, "m/s")
    if np.any(vx <= 0):
        raise OperatingPointError(f"v_x must be finite and > 0 m/s, got {vx[vx <= 0][0]}")
    de = _as_batch("delta", delta, t.size, "rad")
    x0 = _as_batch("x0", x0, 5, "SI: m/s, rad/s, m, m, rad")
    sizes = {a.shape[0] for a in (p, vx, de, x0)} - {1}
    if len(sizes) > 1:
        raise ManeuverError(
            "batched arguments must share n_batch: params, v_x, delta, x0 have "
            f"{p.shape[0]}, {vx.shape[0]}, {de.shape[0]}, {x0.shape[0]}"
        )
    return p, t, vx, de, x0, (sizes.pop() if sizes else 1)


def decay_rate_bound(params, v_x):
    r"""Bound on the decay rates of the lateral modes of eq. (1.14) [1/s]: :math:`\rho / v_x`.

    :math:`\rho/v_x = |A_{11}| + |A_{22}|` with :math:`\rho = (C_{\alpha f} +
    C_{\alpha r})/m + (a_1^2 C_{\alpha f} + a_2^2 C_{\alpha r})/I_z`: the
    stiffness every fixed-step scheme must resolve, the fast engine's here
    (:data:`MAX_STIFF_STEP`) and the closed-loop kernel's
    (:func:`lazyveh_ctrl.core.closedloop.fastest_rate`).

    Parameters
    ----------
    params : array_like, shape (6,) or (n, 6)
        Vehicle parameters (:data:`~lazyveh_ctrl.core.conventions.PARAM_NAMES`).
    v_x : float or array_like
        Speed [m/s], > 0, broadcast against the cars.

    Returns
    -------
    ndarray
        [1/s], per car (and speed).
    """
    m, iz, (c_beta, _, _, d_r, _, _) = base_coefficients(np.asarray(params, dtype=float))
    return (-c_beta / m + -d_r / iz) / np.asarray(v_x, dtype=float)


def check_internal_steps(total: float, rate: float, step: float, who: str) -> None:
    """Refuse a run of more than :data:`MAX_INTERNAL_STEPS` steps, naming the stiffness.

    Parameters
    ----------
    total : float
        Internal steps the run would take.
    rate : float
        The fastest decay rate it must resolve [1/s].
    step : float
        The step that needs [s].
    who : str
        The integrator, for the message ("the fast engine").

    Raises
    ------
    ManeuverError
        ``total`` above :data:`MAX_INTERNAL_STEPS`.
    """
    if not total <= MAX_INTERNAL_STEPS:
        raise ManeuverError(
            f"{who} would take {total:.3g} internal steps for this run, above the "
            f"limit {MAX_INTERNAL_STEPS:g}: the car's yaw and side-slip modes decay at up to "
            f"{rate:.3g} 1/s, which needs steps of {step:.3g} s; check the vehicle (its yaw "
            "inertia against its mass and cornering stiffness)")


def _substeps(p, t, vx, substeps, stiff_step=MAX_STIFF_STEP):
    """Number of internal steps per interval of ``timepts`` (``h rho / v <= stiff_step``)."""
    n = t.size - 1
    if substeps is not None:
        if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer):
            raise TypeError(f"substeps must be an int or None, got {type(substeps).__name__}")
        if substeps < 1:
            raise ManeuverError(f"substeps must be >= 1, got {substeps}")
        return np.full(n, int(substeps))
    # |A_11| + |A_22| = rho / v_x bounds the decay rates of eq. (1.14).
    rho = float(np.max(decay_rate_bound(p, 1.0)))
    v_low = np.min(np.minimum(vx[:, :-1], vx[:, 1:]), axis=0)
    h_max = np.minimum(MAX_STEP, stiff_step * v_low / rho)
    steps = np.ceil(np.diff(t) / h_max * (1 - 1e-12))
    check_internal_steps(float(np.sum(steps)), rho / float(np.min(v_low)),
                         float(np.min(h_max)), "the fast engine")
    return np.maximum(1, steps.astype(int))


def _stiff_bounds(vx):
    """The bound on ``h rho / v`` of each interval of a run whose speed varies, (n_t - 1,).

    :data:`MAX_STIFF_STEP` where any car's speed changes on the interval (its Magnus
    steps), :data:`MAX_STIFF_STEP_LPV` where every car's is constant (exact maps; the
    order-6 quadrature of ``X, Y``).
    """
    changes = np.any(vx[:, 1:] != vx[:, :-1], axis=0)
    return np.where(changes, MAX_STIFF_STEP, MAX_STIFF_STEP_LPV)


def _refine(t, m, samples):
    """Fine grid with ``m[k]`` equal steps in interval ``k``; linear resampling."""
    if np.all(m == 1):
        return t, samples, slice(None)
    k = np.repeat(np.arange(t.size - 1), m)
    frac = (np.arange(k.size) - np.repeat(np.cumsum(m) - m, m)) / m[k]
    tf = np.append(t[k] + frac * np.diff(t)[k], t[-1])
    out = [np.concatenate([s[:, k] + frac * np.diff(s, axis=1)[:, k], s[:, -1:]], axis=1)
           for s in samples]
    return tf, out, np.append(0, np.cumsum(m))


def _generator(p, v):
    """Generator ``L(v_x)`` of ``w = (v_y, r, psi, delta, delta_dot)``, shape (..., 5, 5)."""
    a, b = state_matrices(p, v)
    g = np.zeros(a.shape[:-2] + (5, 5))
    g[..., :2, :2] = a
    g[..., :2, 3] = b
    g[..., 2, 1] = 1.0
    g[..., 3, 4] = 1.0
    return g


def _comm(x, y):
    return x @ y - y @ x


def _step_maps(p, va, vb, h):
    """Transition matrices ``exp(Omega)`` of one step, shape (n, 5, 5).

    Sixth-order Magnus expansion with three Gauss nodes (Blanes, Casas & Ros,
    BIT 40, 2000). ``p`` is (n, 6), ``va, vb, h`` are (n,).
    """
    hh = h[:, None, None]
    if np.array_equal(va, vb):  # constant speed: the middle node is va itself
        return _expm_structured(hh * _generator(p, va + _GAUSS3[1] * (vb - va)))
    l1, l2, l3 = (_generator(p, va + c * (vb - va)) for c in _GAUSS3)
    al1 = hh * l2
    al2 = np.sqrt(15.0) / 3.0 * hh * (l3 - l1)
    al3 = 10.0 / 3.0 * hh * (l3 - 2.0 * l2 + l1)
    c1 = _comm(al1, al2)
    c2 = -_comm(al1, 2.0 * al3 + c1) / 60.0
    omega = al1 + al3 / 12.0 + _comm(-20.0 * al1 - al3 + c1, al2 + c2) / 240.0
    return _expm_structured(omega)


def _expm_structured(omega, terms=18):
    r"""``expm`` of generators with the block structure of :func:`_generator`.

    With :math:`\Omega = [[\Omega_2, 0, F], [q, 0, g], [0, 0, cN]]` (blocks
    ``(v_y, r)``, ``psi``, ``(delta, delta_dot)``; ``N`` nilpotent) the rows
    ``(v_y, r, psi)`` of the exponential are sums of
    :math:`\varphi_j(\Omega_2) = \sum_k \Omega_2^k / (k + j)!`, here by
    Taylor series (vectorised; scipy's ``expm`` loops over a stack).
    Generators with :math:`\|\Omega_2\|_\infty > 1` go to scipy.
    """
    o2 = omega[:, :2, :2]
    big = np.abs(o2).sum(axis=2).max(axis=1) > 1.0
    out = np.empty(omega.shape)
    out[:, 3:] = 0.0
    if np.any(big):
        out[big] = expm(omega[big])
    if np.all(big):
        return out
    small = ~big
    o2, q = o2[small], omega[small, 2, :2]
    f, g, c = omega[small, :2, 3:], omega[small, 2, 3:], omega[small, 3, 4]
    fact = np.cumprod(np.r_[1.0, np.arange(1.0, terms + 4)])[:, None, None, None]
    power = np.broadcast_to(np.eye(2), o2.shape).copy()
    phi = power / fact[:4]  # phi[j], j = 0..3, updated together (the same operations)
    for k in range(1, terms):
        power = power @ o2
        phi += power / fact[k:k + 4]
    rows = np.zeros((o2.shape[0], 3, 5))
    rows[:, :2, :2] = phi[0]
    rows[:, 2, :2] = np.einsum("ni,nij->nj", q, phi[1])
    rows[:, 2, 2] = 1.0
    p1f = phi[1] @ f
    rows[:, :2, 3] = p1f[:, :, 0]
    rows[:, :2, 4] = p1f[:, :, 1] + c[:, None] * (phi[2] @ f[:, :, :1])[:, :, 0]
    qp2f = np.einsum("ni,nij->nj", q, phi[2] @ f)
    qp3f0 = np.einsum("ni,ni->n", q, (phi[3] @ f[:, :, :1])[:, :, 0])
    rows[:, 2, 3] = qp2f[:, 0] + g[:, 0]
    rows[:, 2, 4] = qp2f[:, 1] + g[:, 1] + c * (qp3f0 + g[:, 0] / 2.0)
    out[small, :3] = rows
    return out


def _step_maps_blocked(p, va, vb, h, block=4096):
    """:func:`_step_maps` in blocks: keeps the temporaries in cache."""
    return np.concatenate([_step_maps(p[i:i + block], va[i:i + block], vb[i:i + block],
                                      h[i:i + block]) for i in range(0, h.size, block)])


#: Highest power of the Taylor series of the step exponentials (norm <= 1: 1/18! < 2^-52).
_TAYLOR_POWER = 17
_INV_FACT = 1.0 / np.cumprod(np.r_[1.0, np.arange(1.0, _TAYLOR_POWER + 1)])
#: Step maps per block of :func:`_lpv_table`: about 60 temporaries of this many doubles
#: stay in the last-level cache, and numpy's per-call cost is spread over enough maps.
_LPV_BLOCK = 16384


def _commutator(a, b):
    """``a b - b a`` of 2x2 matrices given as 4-tuples ``(m00, m01, m10, m11)`` of arrays."""
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    d = a1 * b2 - a2 * b1
    ad, bd = a0 - a3, b0 - b3
    return d, ad * b1 - a1 * bd, a2 * bd - ad * b2, -d


def _mv(a, v):
    """``a v``: a 2x2 matrix (4-tuple) times a 2-vector (2-tuple)."""
    return a[0] * v[0] + a[1] * v[1], a[2] * v[0] + a[3] * v[1]


def _vm(q, a):
    """``q a``: a row 2-vector times a 2x2 matrix."""
    return q[0] * a[0] + q[1] * a[2], q[0] * a[1] + q[1] * a[3]


def _lpv_omega(coef, va, vb, h):
    r"""The sixth-order Magnus generator of a step of eq. (1.14) at a linearly varying speed.

    The generator of :func:`_step_maps` (Blanes, Casas & Ros: three Gauss nodes) written
    on its blocks, componentwise, with :math:`A(v) = P / v - v E` (:math:`E` the unit
    entry (0, 1), :func:`~lazyveh_ctrl.core.model.speed_coefficients`), the steer
    column ``b`` and the constant rows of ``psi`` and ``(delta, delta_dot)``. A
    commutator of two generators :math:`S_i = [[M_i, 0, F_i], [q_i, 0, g_i], [0, 0,
    c_i N]]` is :math:`([M_1, M_2],\ M_1 F_2 - M_2 F_1 + (c_2 F_1 - c_1 F_2) N,\ q_1 M_2
    - q_2 M_1,\ q_1 F_2 - q_2 F_1 + (c_2 g_1 - c_1 g_2) N,\ 0)`; the Gauss differences
    ``al2, al3`` have only their ``M`` block, and the steer enters by ``b`` alone.

    Returns ``(M, F0, F1, q, g0, g1)``: the 2x2 block (4-tuple), the ``delta`` and
    ``delta_dot`` columns and the ``psi`` row (2-tuples) and the ``psi`` row's two input
    entries; the ``(delta, delta_dot)`` block is ``h N``.
    """
    p00, p01, p10, p11, b0, b1 = coef
    dvab = vb - va
    v1, v2, v3 = (va + c * dvab for c in _GAUSS3)
    f1, f2, f3 = 1.0 / v1, 1.0 / v2, 1.0 / v3
    # The M blocks of al1 = h L(v2), al2 = X, al3 = Y lie in span(P, E), and [P, E] = K;
    # the scalars (per step) go with the car's matrices (per vehicle):
    # M1 = hf P - hv E, X = xf P - xv E, Y = yf P - yv E, C1 = [M1, X] = s1 K
    hf, hv = h * f2, h * v2
    k2, k3 = np.sqrt(15.0) / 3.0 * h, 10.0 / 3.0 * h
    xf, xv = k2 * (f3 - f1), k2 * (v3 - v1)
    yf, yv = k3 * (f3 - 2.0 * f2 + f1), k3 * (v3 - 2.0 * v2 + v1)
    s1 = hv * xf - hf * xv
    k00, k01 = -p10, p00 - p11  # K = [[k00, k01], [0, -k00]]
    pb0, pb1 = p00 * b0 + p01 * b1, p10 * b0 + p11 * b1  # P b; E b = (b1, 0)

    def span(cp, ce, ck=None):
        """The matrix cp P - ce E (+ ck K), componentwise."""
        if ck is None:
            return p00 * cp, p01 * cp - ce, p10 * cp, p11 * cp
        return (p00 * cp + k00 * ck, p01 * cp - ce + k01 * ck, p10 * cp,
                p11 * cp - k00 * ck)

    m1 = span(hf, hv)
    x = span(xf, xv)
    xb = (xf * pb0 - xv * b1, xf * pb1)
    # c1 = [al1, al2] = (s1 K, F0 = -h X b, F1 = 0, q = h X[1], g = 0);
    # W = 2 al3 + c1 and D = [al1, W]; T = al2 - D / 60
    w = span(2.0 * yf, 2.0 * yv, s1)
    d_m = _commutator(m1, w)
    t_m = tuple(xi - di / 60.0 for xi, di in zip(x, d_m, strict=True))
    h60 = h / 60.0
    t_f0 = tuple((u + s) * h60 for u, s in zip(_mv(m1, xb), _mv(w, (b0, b1)), strict=True))
    hh60 = h * h60
    t_f1 = (xb[0] * -hh60, xb[1] * -hh60)
    t_q = tuple((u - wi) * h60 for wi, u in zip((w[2], w[3]), _vm((x[2], x[3]), m1),
                                                  strict=True))
    t_g0 = xb[1] * (2.0 * hh60)
    # S = -20 al1 - al3 + c1 (c = -20 h), scaled by 1/240 so that [S, T] is Omega's term
    s240 = 1.0 / 240.0
    s_m = span((-20.0 * hf - yf) * s240, (-20.0 * hv - yv) * s240, s1 * s240)
    h240 = h * s240
    s_f0 = ((20.0 * b0 + xb[0]) * -h240, (20.0 * b1 + xb[1]) * -h240)
    s_q = (x[2] * h240, x[3] * h240 - 20.0 * h240)
    # [S, T] / 240
    st_m = _commutator(s_m, t_m)
    st_f0 = tuple(u - s for u, s in zip(_mv(s_m, t_f0), _mv(t_m, s_f0), strict=True))
    st_f1 = tuple(u + (20.0 * h240) * s for u, s in zip(_mv(s_m, t_f1), t_f0, strict=True))
    st_q = tuple(u - s for u, s in zip(_vm(s_q, t_m), _vm(t_q, s_m), strict=True))
    st_g0 = (s_q[0] * t_f0[0] + s_q[1] * t_f0[1]) - (t_q[0] * s_f0[0] + t_q[1] * s_f0[1])
    st_g1 = (s_q[0] * t_f1[0] + s_q[1] * t_f1[1]) + (20.0 * h240) * t_g0
    # Omega = al1 + al3 / 12 + [S, T] / 240
    om = tuple(mi + si for mi, si in zip(span(hf + yf / 12.0, hv + yv / 12.0), st_m,
                                         strict=True))
    f0 = (h * b0 + st_f0[0], h * b1 + st_f0[1])
    q = (st_q[0], h + st_q[1])
    return om, f0, st_f1, q, st_g0, st_g1


def _structured_rows(om, f0, f1, q, g0, g1, c, out):
    r"""Rows ``(v_y, r, psi)`` of ``expm`` of a structured generator, componentwise, into ``out``.

    :func:`_expm_structured` for a 2x2 block :math:`M` of infinity norm <= 1, with
    :math:`\varphi_j(M) = \alpha_j I + \beta_j M` (Cayley-Hamilton: :math:`M^2 = \tau M
    - \Delta I`, trace :math:`\tau`, determinant :math:`\Delta`): :math:`\varphi_4` by
    Horner's rule on its Taylor series (powers up to :data:`_TAYLOR_POWER` - 4), then
    :math:`\varphi_j = M \varphi_{j+1} + I / j!`, i.e. :math:`\alpha_j = 1/j! - \Delta
    \beta_{j+1}` and :math:`\beta_j = \alpha_{j+1} + \tau \beta_{j+1}`. ``out`` is
    (3, 5) + the components' shape.
    """
    o0, o1, o2, o3 = om
    tau, det = o0 + o3, o0 * o3 - o1 * o2
    alpha, beta = _INV_FACT[_TAYLOR_POWER], 0.0
    for k in range(_TAYLOR_POWER - 1, 3, -1):
        alpha, beta = _INV_FACT[k] - beta * det, alpha + beta * tau
    phi = [None] * 5
    phi[4] = alpha, beta
    for j in range(3, -1, -1):
        alpha, beta = _INV_FACT[j] - det * beta, alpha + tau * beta
        phi[j] = alpha, beta
    (a0, b0), (a1, b1), (a2, b2), (a3, b3) = phi[:4]
    mf0, mf1 = _mv(om, f0), _mv(om, f1)
    qm = _vm(q, om)
    out[0, 0] = a0 + b0 * o0
    out[0, 1] = b0 * o1
    out[1, 0] = b0 * o2
    out[1, 1] = a0 + b0 * o3
    out[:2, 2] = 0.0
    out[2, 2] = 1.0
    for i in range(2):
        out[2, i] = a1 * q[i] + b1 * qm[i]
        out[i, 3] = a1 * f0[i] + b1 * mf0[i]
        out[i, 4] = (a1 * f1[i] + b1 * mf1[i]) + c * (a2 * f0[i] + b2 * mf0[i])
    qf0, qf1 = q[0] * f0[0] + q[1] * f0[1], q[0] * f1[0] + q[1] * f1[1]
    qmf0, qmf1 = qm[0] * f0[0] + qm[1] * f0[1], qm[0] * f1[0] + qm[1] * f1[1]
    out[2, 3] = (a2 * qf0 + b2 * qmf0) + g0
    out[2, 4] = (a2 * qf1 + b2 * qmf1) + g1 + c * ((a3 * qf0 + b3 * qmf0) + g0 / 2.0)
    return out


def _lpv_table(p, va, vb, h, out):
    """Rows of the step maps from ``va`` to ``vb`` [m/s] over ``h`` [s] into ``out`` (N, 3, 5, c).

    ``p`` is (c, 6); ``va, vb, h`` broadcast to (N, c) (steps, vehicles). The sixth-order
    Magnus map of :func:`_step_maps` (:func:`_lpv_omega`, :func:`_structured_rows`),
    componentwise, in blocks of about :data:`_LPV_BLOCK` maps; a step whose 2x2 block has
    infinity norm > 1 (a stiff step) goes to scipy's ``expm``. Each map's operations do not
    depend on the others, so a vehicle's maps are the same in a batch and alone.
    """
    nk, nc = out.shape[0], out.shape[3]
    coef = [np.asarray(c, dtype=float)[None, :] for c in speed_coefficients(p)]
    va, vb, h = (np.broadcast_to(a, (nk, nc)) for a in (va, vb, h))
    cars = max(1, min(nc, _LPV_BLOCK))
    keys = max(1, _LPV_BLOCK // cars)
    for c0 in range(0, nc, cars):
        cs = slice(c0, c0 + cars)
        # one vehicle's coefficients as Python floats: the same products, fewer calls
        cb = [c[:, cs] if c.shape[1] > 1 else float(c[0, 0]) for c in coef]
        for k0 in range(0, nk, keys):
            ks = slice(k0, k0 + keys)
            hb = h[ks, cs]
            om = _lpv_omega(cb, va[ks, cs], vb[ks, cs], hb)
            view = out[ks, :, :, cs].transpose(1, 2, 0, 3)
            _structured_rows(*om, hb, view)
            o = om[0]
            big = np.maximum(np.abs(o[0]) + np.abs(o[1]), np.abs(o[2]) + np.abs(o[3])) > 1.0
            if np.any(big):
                _stiff_maps(om, hb, big, view)


def _stiff_maps(om, h, big, view):
    """The maps of the generators ``big`` of a block of :func:`_lpv_table` by ``expm``."""
    m, f0, f1, q, g0, g1 = om

    def pick(a):
        return np.broadcast_to(a, big.shape)[big]

    gen = np.zeros((int(big.sum()), 5, 5))
    for i in range(2):
        gen[:, i, 0], gen[:, i, 1] = pick(m[2 * i]), pick(m[2 * i + 1])
        gen[:, i, 3], gen[:, i, 4], gen[:, 2, i] = pick(f0[i]), pick(f1[i]), pick(q[i])
    gen[:, 2, 3], gen[:, 2, 4], gen[:, 3, 4] = pick(g0), pick(g1), pick(h)
    view[:, :, big] = expm(gen)[:, :3].transpose(1, 2, 0)


def _unique_rows(keys):
    """``np.unique(keys, axis=0, return_index=True, return_inverse=True)[1:]``, faster.

    The same lexicographic order of the distinct rows, the first occurrence of
    each (a stable sort) and the index of every row's distinct row; finite keys.
    """
    order = np.lexsort(keys.T[::-1])
    ranked = keys[order]
    new = np.empty(len(keys), bool)
    new[0] = True
    np.any(ranked[1:] != ranked[:-1], axis=1, out=new[1:])
    key = np.empty(len(keys), np.intp)
    key[order] = np.cumsum(new) - 1
    return order[new], key


def _step_table(p, vx, h):
    """Step maps of all vehicles; returns ``table`` (n_keys, 3, 5, n) and ``key`` (n_steps,).

    The map of step ``k`` for vehicle ``b`` is ``table[key[k], :, :, b]``: rows
    ``(v_y, r, psi)``, columns ``(v_y, r, psi, delta_k, delta slope)``
    (:func:`_lpv_table`). With one speed history for all vehicles, maps are
    computed once per distinct ``(v_x start, v_x end, step)``; with one per
    vehicle, once per step.
    """
    n = max(p.shape[0], vx.shape[0])
    if vx.shape[0] == 1:
        first, key = _unique_rows(np.column_stack([vx[0, :-1], vx[0, 1:],
                                                   np.round(h / _STEP_QUANTUM)]))
        table = np.empty((first.size, 3, 5, n))
        _lpv_table(p, vx[0, first, None], vx[0, first + 1, None], h[first, None], table)
        return table, key.ravel()
    table = np.empty((h.size, 3, 5, n))
    _lpv_table(p, vx[:, :-1].T, vx[:, 1:].T, h[:, None], table)
    return table, np.arange(h.size)


def _recursion_blocks(p, vx, x0, de, h, dest):
    """The step recursion of many traces, with the step maps made per block of steps.

    States ``(v_y, r, psi)`` at all grid points into ``dest``, three vehicle-major (n,
    n_f) arrays; ``p`` is (n or 1, 6), ``vx`` (1 or n, n_f), ``de`` (n_f, n or 1). A loop
    over time, numpy over the batch (its column writes stay in cache). The maps of a
    shared speed history that serve several steps (its constant stretches) are made
    once; the others for a block of about :data:`_BLOCK_POINTS` map entries at a time,
    just before the loop needs them, so memory stays that of one block however long
    the run.
    """
    n, n_s = x0.shape[1], h.size
    slope = np.diff(de, axis=0) / h[:, None]
    for row, start in zip(dest, x0, strict=True):
        row[:, 0] = start
    if vx.shape[0] == 1:
        first, key = _unique_rows(np.column_stack([vx[0, :-1], vx[0, 1:],
                                                   np.round(h / _STEP_QUANTUM)]))
        key = key.ravel()
        rep = np.flatnonzero(np.bincount(key, minlength=first.size) > 1)
        cache = np.empty((rep.size, 3, 5, n))
        _lpv_table(p, vx[0, first[rep], None], vx[0, first[rep] + 1, None],
                   h[first[rep], None], cache)
        slot = np.full(first.size, -1)
        slot[rep] = np.arange(rep.size)
        slot = slot[key]
        va, vb = vx[0, :-1, None], vx[0, 1:, None]
    else:
        cache, slot = None, np.full(n_s, -1)
        va, vb = vx[:, :-1].T, vx[:, 1:].T
    size = max(1, min(n_s, _BLOCK_POINTS // (15 * n)))
    block = np.empty((size, 3, 5, n))
    vy, r, psi = x0
    out_vy, out_r, out_psi = dest
    for k0 in range(0, n_s, size):
        k1 = min(n_s, k0 + size)
        todo = np.flatnonzero(slot[k0:k1] < 0) + k0
        if todo.size:
            _lpv_table(p, va[todo], vb[todo], h[todo, None], block[:todo.size])
        where = np.cumsum(slot[k0:k1] < 0) - 1
        for k in range(k0, k1):
            c = cache[slot[k]] if slot[k] >= 0 else block[where[k - k0]]
            d, s = de[k], slope[k]
            vy, r, psi = (
                c[0, 0] * vy + c[0, 1] * r + c[0, 3] * d + c[0, 4] * s,
                c[1, 0] * vy + c[1, 1] * r + c[1, 3] * d + c[1, 4] * s,
                psi + c[2, 0] * vy + c[2, 1] * r + c[2, 3] * d + c[2, 4] * s,
            )
            out_vy[:, k + 1], out_r[:, k + 1], out_psi[:, k + 1] = vy, r, psi


def _recursion_banded(p, vx, x0, de, h, dest):
    """The step recursion by one banded solve: ``(v_y, r)`` of all traces at once.

    The step maps of all steps (:func:`_step_table`), then the recursion of every trace
    as one unit lower-triangular banded system (LAPACK ``dtbtrs``: forward substitution,
    the traces' blocks uncoupled) and ``psi`` by a running sum, vectorised over the
    traces: a few calls per run instead of a few per step. Memory is that of the maps of
    all steps (15 doubles a step and trace).
    """
    n, n_s = x0.shape[1], h.size
    table, key = _step_table(p, vx, h)
    slope = np.diff(de, axis=0) / h[:, None]
    d = de[:-1]

    def entry(i, j):
        return table[:, i, j][key]  # (n_s, n)

    ab = np.zeros((4, n, 2 * (n_s + 1)))
    ab[0] = 1.0
    for row, col, i, j in ((2, 0, 0, 0), (3, 0, 1, 0), (1, 1, 0, 1), (2, 1, 1, 1)):
        # not np.negative(..., out=ab[...]): numpy 2.4.6 writes wrong values into this
        # strided view from a transposed (n_s, 8) input (exactly 8 traces, n_s >~ 5000)
        ab[row, :, col:-2:2] = -entry(i, j).T
    rhs = np.empty((n, n_s + 1, 2))
    rhs[:, 0] = x0[:2].T
    for i in range(2):
        force = entry(i, 3) * d
        force += entry(i, 4) * slope
        rhs[:, 1:, i] = force.T
    sol, info = lapack.dtbtrs(ab.reshape(4, -1), rhs.reshape(-1, 1), uplo="L", diag="U",
                              overwrite_b=1)
    if info != 0:  # pragma: no cover - a unit diagonal cannot be singular
        raise RuntimeError(f"dtbtrs failed with info={info}")
    sol = sol.reshape(n, n_s + 1, 2)
    out_vy, out_r, out_psi = dest
    out_vy[...], out_r[...] = sol[:, :, 0], sol[:, :, 1]
    # psi_(k+1) = psi_k + c_k (v_y,k, r_k) + e_k u_k, summed in that order
    inc = entry(2, 0) * sol[:, :-1, 0].T
    inc += entry(2, 1) * sol[:, :-1, 1].T
    inc += entry(2, 3) * d
    inc += entry(2, 4) * slope
    out_psi[:, 0] = x0[2]
    out_psi[:, 1:] = inc.T
    np.cumsum(out_psi, axis=1, out=out_psi)


def _positions(p, vx, de, h, vy, r, psi, xy0, out_x, out_y):
    r"""``X, Y`` by the order-4 two-point Hermite quadrature of eqs. (1.52)-(1.53).

    Arrays are vehicle-major, (n, n_f); ``vx, de`` may be (1, n_f), ``h`` is
    (n_f - 1,) and ``xy0`` (2, n). Results go to ``out_x, out_y`` (n, n_f).
    The step integral of
    :math:`f = \dot X` (and of :math:`\dot Y`) is
    :math:`\frac{h}{2}(f_0 + f_1) + \frac{h^2}{12}(f'_0 - f'_1)`, with the
    one-sided derivatives inside the step taken exactly from the ODE.
    """
    m, _, (c_beta, c_r, _, _, c_delta, _) = base_coefficients(p[:, None, :])
    # dv_y/dt of eq. (1.14)
    dvy = (c_beta / m / vx) * vy
    dvy += (c_r / m / vx - vx) * r
    dvy += c_delta / m * de
    cos, sin = np.cos(psi), np.sin(psi)
    fx = vx * cos
    fx -= vy * sin
    fy = vx * sin
    fy += vy * cos
    # derivatives of fx, fy without the v_x' terms (those jump at breakpoints)
    qx = r * fy
    qx += dvy * sin
    qx *= -1.0
    qy = r * fx
    qy += dvy * cos
    sv = np.diff(vx, axis=1) / h
    for f, q, g, z0, z in ((fx, qx, cos, xy0[0], out_x), (fy, qy, sin, xy0[1], out_y)):
        quad = q[:, :-1] - q[:, 1:]
        quad += sv * (g[:, :-1] - g[:, 1:])
        quad *= h**2 / 12.0
        quad += (f[:, :-1] + f[:, 1:]) * (0.5 * h)
        z[:, 0] = z0
        np.cumsum(quad, axis=1, out=z[:, 1:])
        z[:, 1:] += z0[:, None]


def _positions_lpv(p, vx, de, h, vy, r, psi, xy0, out_x, out_y, ws):
    r"""``X, Y`` of :func:`_positions`, the same quadrature in telescoped form, in scratch.

    With :math:`E = e^{i\psi}`, :math:`P = v_x + i v_y`, :math:`Q = -r v_y + i (r v_x +
    \dot v_y)` (so :math:`\dot Z = E P` and, but for the speed's slope :math:`s_k` on
    step :math:`k`, :math:`\ddot Z = E Q`), the steps :math:`h_k` before and after
    point :math:`j` (:math:`h_{-1} = h_{n-1} = 0`), the Hermite sums of
    :func:`_positions` are

    .. math:: Z_K = Z_0 + \sum_{j \le K} E_j \Bigl(\frac{h_{j-1} + h_j}{2} P_j
              + \frac{h_j^2 - h_{j-1}^2}{12} Q_j\Bigr)
              - E_K \Bigl(\frac{h_K}{2} P_K + \frac{h_K^2}{12} Q_K\Bigr)
              + \sum_{k < K} \frac{h_k^2}{12} s_k (E_k - E_{k+1}).

    Arrays as in :func:`_positions`; scratch from ``ws`` (a :class:`_Workspace`), whose
    reuse keeps fresh memory from being faulted in on every block.
    """
    m, _, (c_beta, c_r, _, _, c_delta, _) = base_coefficients(p[:, None, :])
    # a uniform grid up to the rounding of its times (as _uniform_step): its mean step,
    # whose sum is the run's length, and scalar weights (the sums telescope to the ends)
    h0 = float(np.mean(h))
    uniform = bool(np.max(np.abs(h - h0)) <= 1e-12 * h0)
    if uniform:
        half, twelfth, weight = 0.5 * h0, h0 * h0 / 12.0, h0
    else:
        before, after = np.zeros(h.size + 1), np.zeros(h.size + 1)
        before[1:], after[:-1] = h, h
        half, twelfth, weight = 0.5 * after, after**2 / 12.0, 0.5 * (before + after)
    cos, sin, p_r, p_i, e_r, e_i, tmp = (
        ws.get(k, vy.shape) for k in ("cos", "sin", "p_r", "p_i", "e_r", "e_i", "tmp"))
    np.cos(psi, out=cos)
    np.sin(psi, out=sin)
    # E a with a = h/2 P + h^2/12 Q (h the step after the point), Q = -r v_y + i (C_beta
    # v_y / v_x + C_r r / v_x + C_delta delta) / m by eq. (1.14) (the r v_x of Q cancels
    # against the -v_x r of dv_y/dt)
    np.multiply(vy, c_beta / m, out=p_i)
    p_i += np.multiply(r, c_r / m, out=tmp)
    p_i /= vx
    p_i += np.multiply(de, c_delta / m, out=tmp)
    q_i = p_i
    if not uniform:  # where (h_j^2 - h_(j-1)^2) / 12 Q enters
        curve = np.flatnonzero(after != before)
        q_curve = (-(r[:, curve] * vy[:, curve]), q_i[:, curve].copy())
    q_i *= twelfth
    q_i += np.multiply(vy, half, out=tmp)
    np.multiply(r, vy, out=p_r)
    p_r *= -twelfth
    p_r += half * vx
    np.multiply(cos, p_r, out=e_r)
    e_r -= np.multiply(sin, p_i, out=tmp)
    np.multiply(sin, p_r, out=e_i)
    e_i += np.multiply(cos, p_i, out=tmp)
    # E P times the weights of the sum
    wvx = weight * vx
    np.multiply(vy, weight, out=p_i)
    np.multiply(cos, wvx, out=out_x)
    out_x -= np.multiply(sin, p_i, out=tmp)
    np.multiply(sin, wvx, out=out_y)
    out_y += np.multiply(cos, p_i, out=tmp)
    if uniform:
        # weights h and h^2/12 everywhere: the ends' own weights (h/2, +-h^2/12 Q) make
        # Z_K = Z_0 - h F_0 + a_0 + h sum_(j <= K) F_j - a_K (as _positions_uniform)
        start = (e_r[:, 0] - out_x[:, 0], e_i[:, 0] - out_y[:, 0])
        xy0 = (xy0[0] + start[0], xy0[1] + start[1])
    elif curve.size:
        c = ((after**2 - before**2) / 12.0)[curve]
        c_r, c_i = c * q_curve[0], c * q_curve[1]
        cc, sc = cos[:, curve], sin[:, curve]
        out_x[:, curve] += cc * c_r - sc * c_i
        out_y[:, curve] += sc * c_r + cc * c_i
    slope = np.diff(vx, axis=1) * (h / 12.0)  # h_k^2 / 12 s_k
    for z, ea, e, z0 in ((out_x, e_r, cos, xy0[0]), (out_y, e_i, sin, xy0[1])):
        np.cumsum(z, axis=1, out=z)
        z -= ea
        z += z0[:, None]
        w = np.subtract(e[:, :-1], e[:, 1:], out=tmp[:, :-1])
        w *= slope
        np.cumsum(w, axis=1, out=w)
        z[:, 1:] += w


def _positions_lpv6(p, vx, de, h, vy, r, psi, xy0, out_x, out_y, ws):
    r"""``X, Y`` of eqs. (1.52)-(1.53) by the two-point Hermite quadrature of order 6.

    The step integral of :math:`f = \dot Z = \dot X + i \dot Y = E P` (:math:`E =
    e^{i\psi}`, :math:`P = v_x + i v_y`) is

    .. math:: \int_{t_k}^{t_{k+1}} f\,dt = \frac{h}{2}(f_0 + f_1)
              + \frac{h^2}{10}(f'_0 - f'_1) + \frac{h^3}{120}(f''_0 + f''_1)
              - \frac{h^7}{100800} f^{(6)}(\xi),

    with :math:`f' = E(i r P + \dot P)` and :math:`f'' = E(-r^2 P + 2 i r \dot P + i
    \dot r P + \ddot P)` taken exactly from eq. (1.14) inside the step (one-sided at its
    ends: the slopes :math:`s_v, s_\delta` of the inputs are the step's). With
    :math:`\dot v_y = u / v_x - v_x r + b_1 \delta`, :math:`u = P_{11} v_y + P_{12} r`
    (:func:`~lazyveh_ctrl.core.model.speed_coefficients`) and
    :math:`\ddot v_y = G + s_v H + b_1 s_\delta`, every end value is a part without the
    slopes (summed over the points, the sums telescoping as in :func:`_positions_lpv`)
    plus the slopes times :math:`E`, :math:`i E (2 r + H)` and :math:`i b_1 E` (summed
    per step). Against order 4 (:func:`_positions`) the error falls from
    :math:`(h\lambda)^4 / 720` to :math:`(h\lambda)^6 / 100800` of a mode of rate
    :math:`\lambda`, which lets a varying speed keep its samples as steps
    (:data:`MAX_STIFF_STEP_LPV`). Arrays as in :func:`_positions`; scratch from ``ws``.
    """
    p00, p01, p10, p11, b0, b1 = (np.asarray(c)[:, None] for c in speed_coefficients(p))
    n_f = vy.shape[1]
    before, after = np.zeros(n_f), np.zeros(n_f)
    before[1:], after[:-1] = h, h
    w_f, a_f = 0.5 * (before + after), 0.5 * after
    w_s, a_s = (before**3 + after**3) / 120.0, after**3 / 120.0
    a_d = after**2 / 10.0
    u, vy1, r1, g, c1, c2, cos, sin, tmp = (
        ws.get(k, vy.shape) for k in ("u", "vy1", "r1", "g", "c1", "c2", "cos", "sin", "tmp"))
    inv = 1.0 / vx
    # u, dv_y/dt, dr/dt of eq. (1.14)
    np.multiply(p00, vy, out=u)
    u += np.multiply(p01, r, out=tmp)
    np.multiply(u, inv, out=vy1)
    vy1 -= np.multiply(vx, r, out=tmp)
    vy1 += np.multiply(b0, de, out=tmp)
    np.multiply(p10, vy, out=r1)
    r1 += np.multiply(p11, r, out=tmp)
    r1 *= inv
    r1 += np.multiply(b1, de, out=tmp)
    # G = (P_11 dv_y + P_12 dr) / v_x - v_x dr; H = -(u / v_x^2 + r), into u
    np.multiply(p00, vy1, out=g)
    g += np.multiply(p01, r1, out=tmp)
    g *= inv
    g -= np.multiply(vx, r1, out=tmp)
    u *= inv
    u *= inv
    u += r
    # f'' without the slopes: E (c1 + i c2), c1 = -(r^2 v_x + 2 r dv_y + dr v_y),
    # c2 = dr v_x + G - r^2 v_y
    np.multiply(r, vx, out=c1)
    c1 += np.multiply(vy1, 2.0, out=tmp)
    c1 *= r
    c1 += np.multiply(r1, vy, out=tmp)
    c1 *= -1.0
    np.multiply(r1, vx, out=c2)
    c2 += g
    np.multiply(r, r, out=tmp)
    tmp *= vy
    c2 -= tmp
    np.cos(psi, out=cos)
    np.sin(psi, out=sin)
    # the slopes' parts, per step: s_v (h^2/10 (E_k - E_k+1) + h^3/120 i (J_k + J_k+1)) +
    # s_delta h^3/120 i b_1 (E_k + E_k+1), J = E (2 r + H) = E (2 r - u)
    # (on every step, as views: a step of constant inputs adds zeros)
    sv, sd = np.diff(vx, axis=1) / h, np.diff(de, axis=1) / h
    h2, h3 = h**2 / 10.0, h**3 / 120.0
    svk, sdk, sv3 = sv * h2, sd * (h3 * b0), sv * h3
    steps = (vy.shape[0], n_f - 1)
    t_x, t_y, t_1 = (ws.get(k, steps) for k in ("t_x", "t_y", "t_1"))
    q, jx, jy = (ws.get(k, vy.shape) for k in ("q", "jx", "jy"))
    np.multiply(r, 2.0, out=q)
    q -= u
    np.multiply(cos, q, out=jx)
    np.multiply(sin, q, out=jy)
    for out, e, other, j, sign in ((t_x, cos, sin, jy, -1.0), (t_y, sin, cos, jx, 1.0)):
        np.subtract(e[:, :-1], e[:, 1:], out=out)
        out *= svk
        np.add(j[:, :-1], j[:, 1:], out=t_1)
        t_1 *= sv3
        if sign < 0:
            out -= t_1
        else:
            out += t_1
        np.add(other[:, :-1], other[:, 1:], out=t_1)
        t_1 *= sdk
        if sign < 0:
            out -= t_1
        else:
            out += t_1
    # the sum over the points: E (w_f P + w_s (c1 + i c2)) (+ w_d D where the steps change)
    # minus the last point's own share, E (a_f P + a_s (c1 + i c2) + a_d D), with
    # D = E (-r v_y + i (r v_x + dv_y)) the slope-free part of f'
    d_r = np.multiply(r, vy, out=g)
    d_r *= -1.0
    d_i = np.multiply(r, vx, out=u)
    d_i += vy1
    e_r, e_i = vy1, r1
    np.multiply(c1, a_s, out=e_r)
    e_r += a_f * vx
    e_r += np.multiply(d_r, a_d, out=tmp)
    np.multiply(c2, a_s, out=e_i)
    e_i += np.multiply(vy, a_f, out=tmp)
    e_i += np.multiply(d_i, a_d, out=tmp)
    c1 *= w_s
    c1 += w_f * vx
    c2 *= w_s
    c2 += np.multiply(vy, w_f, out=tmp)
    w_d = (after**2 - before**2) / 10.0
    curve = np.flatnonzero(w_d != 0.0)
    c1[:, curve] += w_d[curve] * d_r[:, curve]
    c2[:, curve] += w_d[curve] * d_i[:, curve]
    np.multiply(cos, c1, out=out_x)
    out_x -= np.multiply(sin, c2, out=tmp)
    np.multiply(sin, c1, out=out_y)
    out_y += np.multiply(cos, c2, out=tmp)
    for z, z0 in ((out_x, xy0[0]), (out_y, xy0[1])):
        np.cumsum(z, axis=1, out=z)
        z += z0[:, None]
    out_x -= np.multiply(cos, e_r, out=tmp)
    out_x += np.multiply(sin, e_i, out=tmp)
    out_y -= np.multiply(sin, e_r, out=tmp)
    out_y -= np.multiply(cos, e_i, out=tmp)
    for z, t_z in ((out_x, t_x), (out_y, t_y)):
        np.cumsum(t_z, axis=1, out=t_z)
        z[:, 1:] += t_z


def _uniform_step(t):
    """Step of ``t`` if it is uniform up to rounding, else None."""
    h = (t[-1] - t[0]) / (t.size - 1)
    dev = np.abs(t - (t[0] + h * np.arange(t.size))).max()
    return h if dev <= 64 * np.finfo(float).eps * np.abs(t).max() else None


def _growth(fwd, bwd):
    """Largest ``|fwd|_inf |bwd|_inf`` over a stack of matrices."""
    return np.max(np.abs(fwd).sum(axis=2).max(axis=1) * np.abs(bwd).sum(axis=2).max(axis=1))


def _scan_tables(p, v, h, n_f, max_block):
    r"""Tables of the blocked scan at constant ``v_x``, or None if it would lose accuracy.

    ``p`` is (m, 6), ``v`` (m,); :math:`\Phi` is the exact step map of
    ``(v_y, r, psi)`` and :math:`G` its input columns for ``delta_k`` and the
    slope (:func:`_step_maps`). Returns the block length ``block`` (a power of
    two), ``power`` :math:`= \Phi^i` (m, 3, 2, block) for ``i < block``
    (columns ``v_y, r``; the ``psi`` column is ``(0, 0, 1)``), ``force``
    :math:`= \Phi^{-j-1} G` (m, 3, 2 block), ordered (input, j), and
    ``power_block`` :math:`= \Phi^{block}` (m, 3, 3). The block is the longest
    up to ``max_block`` with :math:`\|\Phi^B\|\,\|\Phi^{-B}\| \le`
    ``_SCAN_GROWTH``, which bounds the rounding of the scan to about that
    factor times the unit roundoff; None if one step already exceeds it.
    """
    maps = _step_maps_blocked(p, v, v, np.full(v.size, h))[:, :3]
    phi = maps[:, :, :3]
    inv = np.linalg.inv(phi)
    if not _growth(phi, inv) <= _SCAN_GROWTH:
        return None
    power = [np.broadcast_to(np.eye(3), phi.shape)[:, None]]
    force = [(inv @ maps[:, :, 3:])[:, None]]
    fwd, bwd, block = phi, inv, 1
    while 2 * block <= min(max_block, n_f):
        fwd2, bwd2 = fwd @ fwd, bwd @ bwd
        if not _growth(fwd2, bwd2) <= _SCAN_GROWTH:
            break
        # Phi^(i + B) = Phi^i Phi^B and Phi^(-j-1-B) = Phi^-B Phi^(-j-1) for i, j < B
        power.append(np.concatenate(power, axis=1) @ fwd[:, None])
        force.append(bwd[:, None] @ np.concatenate(force, axis=1))
        fwd, bwd, block = fwd2, bwd2, 2 * block
    force = np.concatenate(force, axis=1).transpose(0, 2, 3, 1)
    return {"block": block, "power_block": fwd,
            "power": np.concatenate(power, axis=1)[:, :, :, :2].transpose(0, 2, 3, 1).copy(),
            "force": force.reshape(v.size, 3, 2 * block)}


def _scan_inputs(de, h, nbk, block):
    """``delta`` and slope of every step, zero-padded, (n or 1, 2 block, nbk), rows (input, j)."""
    n_f = de.shape[1]
    u = np.zeros((de.shape[0], 2, nbk * block))
    u[:, 0, :n_f - 1] = de[:, :-1]
    u[:, 1, :n_f - 1] = np.diff(de, axis=1) / h
    return u.reshape(-1, 2, nbk, block).transpose(0, 1, 3, 2).reshape(-1, 2 * block, nbk)


def _scan_matrix(inputs, out=None):
    """Inputs ``[j < i] g_(b B + j)``: (n or 1, 2 block, nbk block), columns (b, i).

    ``out``: a scratch array of that shape to fill (a :class:`_Workspace`'s).
    """
    nu, rows, nbk = inputs.shape
    block = rows // 2
    if out is None:
        out = np.empty((nu, rows, nbk * block))
    # each g times 1.0 or 0.0, with long contiguous inner loops
    out.reshape(nu, rows, nbk, block)[...] = inputs[..., None]
    np.multiply(out, _scan_mask(block, nbk), out=out)
    return out


_MASK = {}


def _scan_mask(block, nbk):
    """``[j < i]`` as floats at row ``(input, j)``, column ``(b, i)``; the last one kept."""
    mask = _MASK.get((block, nbk))
    if mask is None:
        mask = np.tile(np.tri(block, k=-1).T, (2, nbk))  # tri[j, i] = j < i
        _MASK.clear()
        _MASK[block, nbk] = mask
    return mask


def _scan_carry(power_block, x0, whole):
    """States at the block starts, (n, 3, nbk), from ``x0`` (n, 3).

    ``s_(b+1) = Phi^B (s_b + whole_b)``; time-major inside, so that every step
    works on contiguous rows.
    """
    n, nbk = x0.shape[0], whole.shape[2]
    if n == 1 and power_block.shape[0] == 1 and whole.shape[0] == 1:
        return _scan_carry_one(power_block[0], x0[0], whole[0])
    whole = np.ascontiguousarray(whole.transpose(2, 1, 0))  # (nbk, 3, n or 1)
    step = np.ascontiguousarray(power_block.transpose(1, 2, 0))  # (3, 3, n or 1)
    start = np.empty((nbk, 3, n))
    start[0] = x0.T
    y = np.empty((3, n))
    for b in range(nbk - 1):
        np.add(start[b], whole[b], out=y)
        nxt = np.multiply(step[:, 0], y[0], out=start[b + 1])
        nxt += step[:, 1] * y[1]
        nxt += step[:, 2] * y[2]
    return start.transpose(2, 1, 0)


def _scan_carry_one(power_block, x0, whole):
    """:func:`_scan_carry` of one trace, on Python floats.

    numpy's per-call cost is several times the arithmetic of a 3x3 step; these
    are the same operations in the same order, so the same rounding.
    """
    (a, b, c), (d, e, f), (g, h, i) = power_block.tolist()
    y0, y1, y2 = x0.tolist()
    out = [(y0, y1, y2)]
    for w0, w1, w2 in whole.T[:-1].tolist():
        u0, u1, u2 = y0 + w0, y1 + w1, y2 + w2
        y0, y1, y2 = a * u0 + b * u1 + c * u2, d * u0 + e * u1 + f * u2, g * u0 + h * u1 + i * u2
        out.append((y0, y1, y2))
    return np.array(out).T[None]


class _Workspace:
    """Scratch arrays of one worker thread, reused over its chunks.

    Fresh memory is slow to fault in (and freed chunks go back to the system),
    so the chunk loops draw their temporaries from here. Workspaces of at most
    :data:`_KEEP_BYTES` go back to a module pool (:func:`_workspaces`) and
    serve the next call too: a single car's run is otherwise dominated by
    faulting in its scratch memory.
    """

    def __init__(self):
        self._bufs = {}

    @property
    def nbytes(self):
        """Bytes held."""
        return sum(b.nbytes for b in self._bufs.values())

    def get(self, name, shape, dtype=float):
        """A scratch array ``name`` of ``shape``; its previous content is garbage."""
        size = math.prod(shape)
        buf = self._bufs.get(name)
        if buf is None or buf.size < size or buf.dtype != dtype:
            buf = self._bufs[name] = np.empty(size, dtype)
        return buf[:size].reshape(shape)


#: Largest workspace kept for the next call [bytes], and most kept.
_KEEP_BYTES = 1 << 23
_KEEP_COUNT = 4
_POOL = queue.SimpleQueue()
#: Cores, read once (os.cpu_count reads the system each call).
_CPUS = os.cpu_count() or 1


def _workspaces(n):
    """``n`` workspaces, from the module pool first."""
    out = []
    for _ in range(n):
        try:
            out.append(_POOL.get_nowait())
        except queue.Empty:
            out.append(_Workspace())
    return out


def _release(workspaces):
    """Return small workspaces to the module pool (at most :data:`_KEEP_COUNT` kept)."""
    for ws in workspaces:
        if ws.nbytes <= _KEEP_BYTES and _POOL.qsize() < _KEEP_COUNT:
            _POOL.put(ws)


def _small_gemm(a, b, out):
    """``a @ b`` into ``out`` by column panels small enough for single-threaded BLAS.

    The caller already runs on all cores; multithreaded BLAS calls from the
    worker threads would oversubscribe them (OpenBLAS threads busy-wait).
    """
    width = max(1, _GEMM_SIZE // (a.shape[0] * a.shape[1]))
    for j in range(0, b.shape[1], width):
        np.matmul(a, b[:, j:j + width], out=out[:, j:j + width])
    return out


def _scan_states(power, force, start, mat, ws):
    r"""States ``(v_y, r, psi)`` of a chunk of vehicles, each (n, nbk block).

    Within block ``b`` the state ``i`` steps in is
    :math:`\Phi^i (s_b + \sum_{j<i} \Phi^{-j-1} G g_{bB+j})`; the sums of all
    blocks are one matrix product of ``force`` with the input matrix ``mat``.
    """
    n, nbk, cols = start.shape[0], start.shape[2], mat.shape[2]
    y = ws.get("y", (n, 3, cols))
    if mat.shape[0] == 1:  # shared inputs: one product for all vehicles
        rows = force.shape[0]
        _small_gemm(force.reshape(-1, force.shape[2]), mat[0], y[:rows].reshape(-1, cols))
    else:
        rows, force = n, np.broadcast_to(force, (n,) + force.shape[1:])
        for i in range(n):
            _small_gemm(force[i], mat[i], y[i])
    y = y.reshape(n, 3, nbk, -1)
    np.add(y[:rows], start[..., None], out=y)
    p = power[:, :, :, None, :]
    vy, r, tmp = (ws.get(k, y.shape[:1] + y.shape[2:]) for k in ("vy", "r", "tmp"))
    for out, i in ((vy, 0), (r, 1)):
        np.multiply(p[:, i, 0], y[:, 0], out=out)
        out += np.multiply(p[:, i, 1], y[:, 1], out=tmp)
    psi = y[:, 2]
    psi += np.multiply(p[:, 2, 0], y[:, 0], out=tmp)
    psi += np.multiply(p[:, 2, 1], y[:, 1], out=tmp)
    return vy.reshape(n, -1), r.reshape(n, -1), psi.reshape(n, -1)


def _positions_uniform(p, vx, de, h, vy, r, psi, xy0, out_x, out_y, ws):
    r"""``X, Y`` of :func:`_positions` for a constant ``v_x`` (n or 1, 1) and a uniform step.

    The Hermite sums telescope: with :math:`E = e^{i\psi}`, :math:`F = \dot X
    + i\dot Y = E(v_x + i v_y)` and :math:`a = \frac h2 (v_x + i v_y) +
    \frac{h^2}{12} w`, :math:`\dot F = E w`,

    .. math:: Z_K = Z_0 - h F_0 + E_0 a_0 + h \sum_{k \le K} F_k - E_K a_K.
    """
    m, _, (c_beta, c_r, _, _, c_delta, _) = base_coefficients(p[:, None, :])
    cos, sin, hvy, fx, fy, ar, ai, tmp = (
        ws.get(k, vy.shape) for k in ("cos", "sin", "hvy", "fx", "fy", "ar", "ai", "tmp"))
    np.cos(psi, out=cos)
    np.sin(psi, out=sin)
    np.multiply(vy, h, out=hvy)
    hvx = h * vx
    # h F: real and imaginary parts apart (strided complex views are slow)
    np.multiply(hvx, cos, out=fx)
    fx -= np.multiply(hvy, sin, out=tmp)
    np.multiply(hvx, sin, out=fy)
    fy += np.multiply(hvy, cos, out=tmp)
    # a = h/2 v_x - h^2/12 r v_y + i (h/2 v_y + h^2/12 (r v_x + dv_y/dt)), eq. (1.14)
    np.multiply(r, vy, out=ar)
    ar *= -h**2 / 12.0
    ar += 0.5 * hvx
    np.multiply(hvy, 0.5 - h * -c_beta / (12.0 * m * vx), out=ai)
    ai += np.multiply(r, h**2 / 12.0 * c_r / (m * vx), out=tmp)
    ai += np.multiply(de, h**2 / 12.0 * c_delta / m, out=tmp)
    # E a, real part into out_x, imaginary part into hvy (dead)
    ea_r, ea_i = np.multiply(cos, ar, out=out_x), np.multiply(sin, ar, out=hvy)
    ea_r -= np.multiply(sin, ai, out=tmp)
    ea_i += np.multiply(cos, ai, out=tmp)
    for f, ea, z0, z in ((fx, ea_r, xy0[0], out_x), (fy, ea_i, xy0[1], out_y)):
        z0 = (z0 - f[:, 0] + ea[:, 0])[:, None]
        np.cumsum(f, axis=1, out=f)
        np.subtract(f, ea, out=z)
        z += z0


def _parallel(run, n, chunk):
    """``run(lo)`` for the chunks ``lo = 0, chunk, ...`` of ``n`` vehicles, on all cores."""
    starts = range(0, n, chunk)
    if len(starts) == 1:
        run(0)
        return
    with ThreadPoolExecutor(max_workers=min(len(starts), _CPUS)) as pool:
        list(pool.map(run, starts))


def _rows(a, lo, hi):
    """Rows ``lo:hi`` of a batched array; unbatched (one row) arrays as they are."""
    return a[lo:hi] if a.shape[0] > 1 else a


def _simulate_scan(tab, p, vx, de, x0, h, keep, out):
    """Constant ``v_x``, uniform grid: blocked scan, vehicle-major, into ``out``."""
    nb, n_f, block = out.shape[0], de.shape[1], tab["block"]
    nbk = -(-n_f // block)
    chunk = max(1, min(-(-nb // _CPUS), _SCAN_POINTS // (nbk * block)))
    inputs = _scan_inputs(de, h, nbk, block)  # (n or 1, 2 block, nbk)
    start = _scan_carry(tab["power_block"], x0[:, [0, 1, 4]], tab["force"] @ inputs)
    workspaces = _workspaces(min(_CPUS, -(-nb // chunk)))
    shared = (_scan_matrix(inputs, workspaces[0].get("shared", (1, 2 * block, nbk * block)))
              if de.shape[0] == 1 else None)
    full = isinstance(keep, slice)

    def run(lo):
        hi = min(nb, lo + chunk)
        ws = pool.get()
        dc = _rows(de, lo, hi)
        mat = (shared if shared is not None else
               _scan_matrix(inputs[lo:hi], ws.get("mat", (hi - lo, 2 * block, nbk * block))))
        vy, r, psi = _scan_states(_rows(tab["power"], lo, hi), _rows(tab["force"], lo, hi),
                                  start[lo:hi], mat, ws)
        vy, r, psi = vy[:, :n_f], r[:, :n_f], psi[:, :n_f]
        o = out[lo:hi]
        big_x, big_y = ((o[:, 2], o[:, 3]) if full else
                        (ws.get("big_x", (hi - lo, n_f)), ws.get("big_y", (hi - lo, n_f))))
        _positions_uniform(_rows(p, lo, hi), _rows(vx, lo, hi)[:, :1], dc, h, vy, r, psi,
                           x0[lo:hi, 2:4].T, big_x, big_y, ws)
        o[:, 0], o[:, 1], o[:, 4] = vy[:, keep], r[:, keep], psi[:, keep]
        if not full:
            o[:, 2], o[:, 3] = big_x[:, keep], big_y[:, keep]
        pool.put(ws)

    pool = queue.SimpleQueue()
    for ws in workspaces:
        pool.put(ws)
    _parallel(run, nb, chunk)
    _release(workspaces)


def _banded_recursion(maps, de, h, x0):
    r"""``(v_y, r, psi)`` of one trace from its step maps, as one banded solve and a sum.

    ``maps`` are the rows ``v_y, r, psi`` of the step maps, ``(a0, a1, _,
    b0, b1)`` each: one map (floats, constant speed) or one per step (arrays
    of ``n_f - 1``, a varying speed). ``x_(k+1) - A_k x_k = B_k u_k`` for
    ``x = (v_y, r)`` interleaved is a unit lower-triangular banded system
    (LAPACK ``dtbtrs``: forward substitution, the sequential recursion's
    rounding); ``psi_(k+1) = psi_k + c_k (v_y,k, r_k) + e_k u_k`` is summed in
    that order. ``de`` is (1, n_f), ``h`` the step(s), ``x0`` (1, 5).
    Returns three (1, n_f) arrays.
    """
    (a00, a01, _, b00, b01), (a10, a11, _, b10, b11), (c0, c1, _, e0, e1) = maps
    n_f = de.shape[1]
    d, slope = de[0, :-1], np.diff(de[0]) / h
    ab = np.zeros((4, 2 * n_f))
    ab[0] = 1.0
    np.negative(a00, out=ab[2, 0:-2:2])
    np.negative(a10, out=ab[3, 0:-2:2])
    np.negative(a01, out=ab[1, 1:-2:2])
    np.negative(a11, out=ab[2, 1:-2:2])
    rhs = np.empty((n_f, 2))
    rhs[0] = x0[0, :2]
    np.multiply(d, b00, out=rhs[1:, 0])
    rhs[1:, 0] += slope * b01
    np.multiply(d, b10, out=rhs[1:, 1])
    rhs[1:, 1] += slope * b11
    sol, info = lapack.dtbtrs(ab, rhs.reshape(-1, 1), uplo="L", diag="U", overwrite_b=1)
    if info != 0:  # pragma: no cover - a unit diagonal cannot be singular
        raise RuntimeError(f"dtbtrs failed with info={info}")
    vy, r = sol.reshape(n_f, 2).T
    psi = np.empty(n_f)
    psi[0] = x0[0, 4]
    np.multiply(vy[:-1], c0, out=psi[1:])
    psi[1:] += r[:-1] * c1
    psi[1:] += d * e0
    psi[1:] += slope * e1
    np.cumsum(psi, out=psi)
    return np.ascontiguousarray(vy)[None], np.ascontiguousarray(r)[None], psi[None]


def _simulate_one(p, vx, de, x0, h, keep, out):
    r"""One trace at constant ``v_x`` on a uniform grid: the step recursion, into ``out``.

    One exact step map (``expm`` of the generator, :func:`_generator`) and the
    recursion over the steps as one unit lower-triangular banded solve (LAPACK
    ``dtbtrs``: forward substitution, the sequential recursion's rounding) for
    ``(v_y, r)``, then ``psi`` by a running sum and ``X, Y`` by
    :func:`_positions_uniform`. For one trace this costs O(n_f) small
    operations; the blocked scan's tables and its (2 block, n_f) input matrix
    are for batches.
    """
    n_f = de.shape[1]
    # the exact step map expm(h L(v_x)) (the constant-speed Magnus step of _step_maps); for
    # one 5x5 generator scipy's expm is several times cheaper than the vectorised Taylor sums
    step = expm(h * _generator(p, vx[:, 0])[0])[:3]  # rows v_y, r, psi
    vy, r, psi = _banded_recursion(step.tolist(), de, h, x0)
    full = isinstance(keep, slice)
    big_x, big_y = (out[:, 2], out[:, 3]) if full else np.empty((2, 1, n_f))
    ws = _workspaces(1)
    _positions_uniform(p, vx[:, :1], de, h, vy, r, psi, x0[:, 2:4].T, big_x, big_y, ws[0])
    _release(ws)
    out[:, 0], out[:, 1], out[:, 4] = vy[:, keep], r[:, keep], psi[:, keep]
    if not full:
        out[:, 2], out[:, 3] = big_x[:, keep], big_y[:, keep]


def _simulate_lpv_one(p, vx, de, x0, tf, keep, out, positions=None):
    r"""One trace on any grid (a varying ``v_x``): its step maps and the recursion, into ``out``.

    The sixth-order Magnus map of every step (:func:`_lpv_omega`,
    :func:`_structured_rows`: one call over all steps, no look-up of distinct
    steps), ``(v_y, r)`` by one unit lower-triangular banded solve (LAPACK
    ``dtbtrs``, forward substitution), ``psi`` by a running sum and ``X, Y`` by
    ``positions``: :func:`_positions_lpv6` where the speed varies, else (None)
    :func:`_positions_lpv`. ``p`` is (1, 6), ``vx, de`` (1, n_f), ``x0`` (1, 5).
    """
    n_f, h = tf.size, np.diff(tf)
    va, vb = vx[0, :-1], vx[0, 1:]
    om = _lpv_omega([float(c[0]) for c in speed_coefficients(p)], va, vb, h)
    maps = np.empty((3, 5, n_f - 1))
    _structured_rows(*om, h, maps)
    o = om[0]
    big = np.maximum(np.abs(o[0]) + np.abs(o[1]), np.abs(o[2]) + np.abs(o[3])) > 1.0
    if np.any(big):
        _stiff_maps(om, h, big, maps)
    vy, r, psi = _banded_recursion(maps, de, h, x0)
    full = isinstance(keep, slice)
    big_x, big_y = (out[:, 2], out[:, 3]) if full else np.empty((2, 1, n_f))
    ws = _workspaces(1)
    (positions or _positions_lpv)(p, vx, de, h, vy, r, psi, x0[:, 2:4].T, big_x, big_y, ws[0])
    _release(ws)
    out[:, 0], out[:, 1], out[:, 4] = vy[:, keep], r[:, keep], psi[:, keep]
    if not full:
        out[:, 2], out[:, 3] = big_x[:, keep], big_y[:, keep]


def _simulate_steps(p, vx, de, x0, tf, keep, out, positions=None):
    """General inputs: step maps and the recursion over steps, into ``out``.

    ``positions`` as in :func:`_simulate_lpv_one`.
    """
    positions = positions or _positions_lpv
    nb, h = out.shape[0], np.diff(tf)
    chunk = max(1, min(-(-nb // _CPUS), _CHUNK_POINTS // tf.size))
    full = isinstance(keep, slice)
    pool = queue.SimpleQueue()
    workspaces = _workspaces(min(_CPUS, -(-nb // chunk)))
    for ws in workspaces:
        pool.put(ws)

    def run(lo):
        hi = min(nb, lo + chunk)
        ws = pool.get()
        pc, vc, dc, xc = (_rows(a, lo, hi) for a in (p, vx, de, x0))
        o = out[lo:hi]
        states = ((o[:, 0], o[:, 1], o[:, 4]) if full else
                  tuple(ws.get(k, (hi - lo, tf.size)) for k in ("s_vy", "s_r", "s_psi")))
        few = hi - lo < _FEW_TRACES and (hi - lo) * h.size <= _BANDED_POINTS
        recursion = _recursion_banded if few else _recursion_blocks
        recursion(pc, vc, xc[:, [0, 1, 4]].T, dc.T, h, states)
        step = _QUAD_POINTS // tf.size + 1
        for b in range(0, hi - lo, step):
            # vehicle-major blocks: whole-array transposed copies thrash the cache
            vy, r, psi = (np.ascontiguousarray(s[b:b + step]) for s in states)
            ob = o[b:b + vy.shape[0]]
            big_x, big_y = ((ob[:, 2], ob[:, 3]) if full else
                            (ws.get("big_x", vy.shape), ws.get("big_y", vy.shape)))
            args = (_rows(pc, b, b + step), _rows(vc, b, b + step), _rows(dc, b, b + step))
            positions(*args, h, vy, r, psi, xc[b:b + step, 2:4].T, big_x, big_y, ws)
            if not full:  # the output samples of the internal grid (take: 4x a fancy index)
                for i, row in enumerate((vy, r, big_x, big_y, psi)):
                    np.take(row, keep, axis=1, out=ob[:, i])
        pool.put(ws)

    _parallel(run, nb, chunk)
    _release(workspaces)


def _simulate_numba(p, vx, de, x0, tf, keep, out):
    """A varying speed on the compiled kernel (:mod:`~lazyveh_ctrl.core.integrate_numba`).

    The maps of a shared speed history are made per distinct step (as
    :func:`_step_table`), per car; cars in chunks on all cores (the kernel releases the
    GIL). A car with a step too stiff for the kernel's Taylor series runs alone on the
    numpy kernel (:func:`_simulate_lpv_one`, scipy's ``expm``), in a batch as alone.
    """
    from lazyveh_ctrl.core import integrate_numba

    nb, h = out.shape[0], np.diff(tf)
    coef = np.ascontiguousarray(np.column_stack(speed_coefficients(p)))
    if vx.shape[0] == 1:
        first, key = _unique_rows(np.column_stack([vx[0, :-1], vx[0, 1:],
                                                   np.round(h / _STEP_QUANTUM)]))
        key = key.ravel()
    else:
        first = key = np.arange(h.size)
    points = np.arange(tf.size) if isinstance(keep, slice) else np.asarray(keep)
    x0 = np.ascontiguousarray(x0)
    vx, de = np.ascontiguousarray(vx), np.ascontiguousarray(de)
    # a few chunks per core (cars cost alike), each worth a thread
    chunk = max(1, -(-nb // (4 * _CPUS)), _QUAD_POINTS // tf.size)

    def run(lo):
        hi = min(nb, lo + chunk)
        stiff = integrate_numba.varying_batch(coef, vx, de, h, x0, first, key, points,
                                              _INV_FACT, out, lo, hi)
        for i in np.flatnonzero(stiff) + lo:
            _simulate_lpv_one(*(_rows(a, i, i + 1) for a in (p, vx, de, x0)), tf, keep,
                              out[i:i + 1], _positions_lpv6)

    _parallel(run, nb, chunk)


def simulate_path(params, timepts, v_x, delta, x0, *, substeps=None,
                  kernel: str = "numpy") -> np.ndarray:
    r"""Simulate the path-augmented bicycle model, eq. (1.55).

    Parameters
    ----------
    params : array_like, shape (6,) or (n_batch, 6)
        Vehicle parameters in the order of :data:`~lazyveh_ctrl.core.conventions.PARAM_NAMES`.
    timepts : array_like, shape (n_t,)
        Strictly increasing time points [s]. All input breakpoints must be in it.
    v_x : array_like, shape (n_t,) or (n_batch, n_t)
        Forward speed [m/s] at ``timepts``, > 0, linear in between.
    delta : array_like, shape (n_t,) or (n_batch, n_t)
        Steer angle [rad] at ``timepts``, linear in between.
    x0 : array_like, shape (5,) or (n_batch, 5)
        Initial state ``(v_y, r, X, Y, psi)`` [m/s, rad/s, m, m, rad].
    substeps : int, optional
        Internal steps per interval of ``timepts``. By default chosen per
        interval so that the internal step is at most :data:`MAX_STEP` s and at
        most ``MAX_STIFF_STEP / (|A_11| + |A_22|)`` for the stiffest vehicle of
        the batch (:data:`MAX_STIFF_STEP_LPV` on the intervals of constant
        speed of a run whose speed varies), so a
        batch may take finer steps than each trace alone; the results then
        differ at the 1e-9 level, not more.
    kernel : {"numpy", "numba"}
        ``"numba"`` (the ``[fast]`` extra, :mod:`lazyveh_ctrl.core.accel`) runs a
        varying speed on the compiled twin
        (:mod:`~lazyveh_ctrl.core.integrate_numba`: the same maps and quadrature,
        each car in one loop), which agrees with the numpy kernel (the default and
        the reference) to about 1e-14 relative and gives each car the same numbers
        in any batch and alone. A constant speed has no compiled twin: both
        kernels run it the same way (the blocked scan is matrix products).

    Returns
    -------
    ndarray, shape (n_batch, 5, n_t)
        States ``(v_y, r, X, Y, psi)``; ``n_batch`` is 1 if nothing is batched.

    Raises
    ------
    ManeuverError
        Bad time grid, input or initial-state shape or non-finite values.
    OperatingPointError
        ``v_x <= 0``.
    VehicleParameterError
        Parameters non-finite or <= 0.
    OptionError
        ``kernel`` not one of :data:`~lazyveh_ctrl.core.accel.KERNELS`, or
        ``"numba"`` without numba (:class:`~lazyveh_ctrl.errors.KernelUnavailableError`).

    Notes
    -----
    Solves eq. (1.14) with :math:`A(v_x)` and eqs. (1.52)-(1.54):

    .. math::

        \dot X = v_x\cos\psi - v_y\sin\psi,\quad
        \dot Y = v_x\sin\psi + v_y\cos\psi,\quad \dot\psi = r

    At constant ``v_x`` the ``(v_y, r, psi)`` steps are exact; with ``v_x``
    ramping they are sixth-order Magnus steps. Against ``solve_ivp`` (DOP853,
    tolerances 1e-12) the errors are below 1e-9 in ``v_y, r`` and 1e-8 m in
    ``X, Y`` over 700 m of travel, and below 1e-11 and 5e-11 m where the
    speed varies (the order-6 quadrature; see ``tests/test_core_integrate.py``).

    Examples
    --------
    Straight driving at 20 m/s covers 20 m per second:

    >>> import numpy as np
    >>> t = np.linspace(0.0, 2.0, 3)
    >>> x = simulate_path([1000, 1, 1.5, 1650, 6e4, 6e4], t, np.full(3, 20.0),
    ...                   np.zeros(3), np.zeros(5))
    >>> x.shape, np.round(x[0, 2], 9).tolist()
    ((1, 5, 3), [0.0, 20.0, 40.0])
    """
    check_kernel(kernel)
    p, t, vx, de, x0, nb = _validate(params, timepts, v_x, delta, x0)
    if vx.shape[0] > 1 and np.all(vx == vx[0]):
        vx = vx[:1]  # one speed profile: share the step maps over the batch
    varying = not np.all(vx == vx[:, :1])
    positions = _positions_lpv6 if varying else None
    stiff = _stiff_bounds(vx) if varying else MAX_STIFF_STEP
    tf, (vx, de), keep = _refine(t, _substeps(p, t, vx, substeps, stiff), (vx, de))
    x0 = np.broadcast_to(x0, (nb, 5))
    out = np.empty((nb, 5, t.size))
    h = _uniform_step(tf)
    tab = None
    if h is not None and nb <= _ONE_BY_ONE and not varying:
        for i in range(nb):  # each trace as alone, bit for bit
            _simulate_one(*(_rows(a, i, i + 1) for a in (p, vx, de, x0)), h, keep,
                          out[i:i + 1])
        return out
    if h is not None and not varying:
        m = max(p.shape[0], vx.shape[0])
        tab = _scan_tables(np.broadcast_to(p, (m, 6)), np.broadcast_to(vx[:, 0], m), h,
                           tf.size, _SCAN_MAX_BLOCK if nb >= _SCAN_FEW else _SCAN_MAX_BLOCK_FEW)
    if tab is not None:
        _simulate_scan(tab, p, vx, de, x0, h, keep, out)
    elif varying and kernel == "numba":
        _simulate_numba(p, vx, de, x0, tf, keep, out)
    elif nb <= _ONE_BY_ONE:
        for i in range(nb):  # each trace as alone, bit for bit
            _simulate_lpv_one(*(_rows(a, i, i + 1) for a in (p, vx, de, x0)), tf, keep,
                              out[i:i + 1], positions)
    else:
        _simulate_steps(p, vx, de, x0, tf, keep, out, positions)
    return out
