"""Transient simulation of the path model (1.55): one entry for every car, one result type.

:func:`simulate` runs one or many (vehicle, maneuver) pairs and returns a
:class:`control.TimeResponseData` with named signals. It is the one place
that decides which plant a car runs on (:func:`is_saturating`): the linear
tire (1.3) gives the chapter's model, eq. (1.14); a saturating tire (Fiala,
Pacejka) the nonlinear path model of :mod:`lazyveh_ctrl.nonlinear`, through
:func:`lazyveh_ctrl.nonlinear.simulate_nonlinear` (the explicit entry of
that plant, which also returns its :math:`a_x` input and the single-car
options). Either way the result has the same signals. The engines are

``"fast"``
    our exact-discretisation kernel, :func:`lazyveh_ctrl.core.integrate.simulate_path`,
    vectorised over the batch (linear tire only);
``"control"``
    :func:`control.input_output_response` on :func:`lazyveh_ctrl.path_model`
    or :func:`lazyveh_ctrl.nonlinear.nonlinear_path_model` (the reference),
    at tight tolerances by default;
``"scipy"``
    :func:`scipy.integrate.solve_ivp` (DOP853) on an independent right-hand
    side, restarted at every kink of the inputs
    (:func:`lazyveh_ctrl.core.integrate.solve_ivp_pieces`); a saturating
    car's maneuvers as one stacked system.

By default (``engine=None``) a linear car runs on ``"fast"``, a saturating
one on the package's DOP853 on floats (``simulate_nonlinear``'s ``"dop853"``,
within 3e-8 m of solve_ivp's DOP853 at 1e-13), or on ``"scipy"`` where the run is stiff
(:func:`default_engine`).

All three see the same inputs: the maneuver sampled at ``timepts`` and linear
between samples (python-control's convention). The default grid contains
every breakpoint of the maneuver, so the inputs are then exactly the
maneuver's.

Large batches
-------------
A full result holds 19 arrays of shape (trace, time) (12 outputs, 5 states,
2 inputs): 10,000 cars on a 35 s maneuver sampled at 0.01 s are 5.3 GB, and
python-control copies them once more. Ask for the outputs you need
(``outputs=["a_y"]``: a light result with those outputs only), and the fast
engine runs the batch in chunks of :data:`CHUNK_TRACES` traces into that
result, so memory is bounded by the result and one chunk. ``max_bytes``
refuses a result larger than the limit before anything is allocated. For
metrics of very many cars (no time series), use
:func:`lazyveh_ctrl.sweep` with ``study="simulate"``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .core import derived
from .core.accel import DEFAULT_KERNEL, check_kernel
from .core.conventions import ENGINES, PATH_OUTPUTS, PATH_STATES
from .core.integrate import (
    DIVERGENCE_BOUND,
    diverged,
    divergence_error,
    input_kinks,
    simulate_path,
    solve_ivp_options,
    solve_ivp_pieces,
)
from .core.model import state_matrices
from .errors import MAX_BYTES, DivergenceError, OptionError, check_memory, check_option
from .maneuvers import DEFAULT_START_NEEDS, Maneuver, check_time_grid, time_grid
from .nonlinear import is_saturating, nonlinear_engine, simulate_nonlinear
from .plant import (
    check_below_critical,
    critical_speeds,
    explain_divergence,
    path_model,
    path_outputs,
)
from .vehicle import Vehicle

if TYPE_CHECKING:
    import control as ct

__all__ = ["CHUNK_TRACES", "MAX_BYTES", "default_engine", "is_saturating", "nonlinear_engine",
           "simulate"]


def _as_list(obj, kind, name):
    if isinstance(obj, kind):
        return [obj], False
    if isinstance(obj, Sequence) and not isinstance(obj, str) and len(obj) > 0 \
            and all(isinstance(o, kind) for o in obj):
        return list(obj), True
    raise TypeError(f"{name} must be a {kind.__name__} or a non-empty sequence of them, "
                    f"got {type(obj).__name__}")


#: Traces per chunk of the fast engine in a large batch.
CHUNK_TRACES = 1024


def default_engine(vehicle: Vehicle, maneuver=None, solve_ivp_kwargs=None) -> str:
    """The engine :func:`simulate` runs a car on when given none: the one dispatch rule.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    maneuver : Maneuver or sequence of Maneuver, optional
        The run, for a saturating car: how stiff it is.
    solve_ivp_kwargs : dict, optional
        Integrator options asked for: a saturating car then runs on ``'scipy'``.

    Returns
    -------
    str
        ``'fast'`` (the exact discretisation of eq. 1.14) for the linear tire.
        For a saturating one (:func:`is_saturating`) ``'dop853'``
        (:func:`~lazyveh_ctrl.nonlinear.simulate_nonlinear`'s DOP853 on floats,
        within 3e-8 m of solve_ivp's DOP853 at rtol 1e-13), unless the run is stiff by
        the ``solve_ivp`` engines' rule
        (:func:`~lazyveh_ctrl.core.integrate.solve_ivp_options`, the lowest
        speed of the maneuvers): then ``'scipy'`` (LSODA), where an explicit
        engine would take many Python-level steps; ``'scipy'`` without a maneuver
        or with ``solve_ivp_kwargs`` (:func:`nonlinear_engine`).

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle
    >>> default_engine(Vehicle.from_preset("chapter"))
    'fast'
    """
    return nonlinear_engine(vehicle, maneuver, solve_ivp_kwargs) if is_saturating(vehicle) \
        else "fast"


def simulate(vehicle, maneuver, *, timepts=None, engine: str | None = None,
             solve_ivp_kwargs: dict | None = None, outputs=None,
             max_bytes: int | None = MAX_BYTES, kernel: str = DEFAULT_KERNEL
             ) -> ct.TimeResponseData:
    """Simulate the path model (1.55) through maneuvers, on each car's own plant.

    Parameters
    ----------
    vehicle : Vehicle or sequence of Vehicle
        The car(s). A car with the linear tire runs on eq. (1.14), one with
        a saturating tire on the nonlinear path model
        (:func:`is_saturating`); a batch may mix them. The maneuvers of one
        saturating car (one object) run in one call
        (:func:`~lazyveh_ctrl.nonlinear.simulate_nonlinear`): on its RK4 each
        maneuver alone, on ``'scipy'`` as one stacked ``solve_ivp`` system,
        which agrees with single runs to the integrator's tolerance, not to
        the last digit (as a linear batch does to the fast engine's steps).
    maneuver : Maneuver or sequence of Maneuver
        The input histories. With sequences, vehicles and maneuvers are
        paired one to one, or one of them is broadcast to the other's length.
    timepts : array_like, optional
        Output times [s]. Default: a 0.01 s grid holding every breakpoint.
    engine : {'fast', 'control', 'scipy'}, optional
        Which integrator (see the module docstring). Default
        :func:`default_engine`: ``'fast'`` for the linear tire, the DOP853 of
        :func:`~lazyveh_ctrl.nonlinear.simulate_nonlinear` (``'dop853'``) for a
        saturating one, ``'scipy'`` for a stiff saturating run; ``'fast'`` is
        the linear model's only.
    solve_ivp_kwargs : dict, optional
        Options for the ``'control'`` and ``'scipy'`` engines (default
        DOP853 with ``rtol=1e-12, atol=1e-13, max_step=0.05``; Radau for a
        stiff run, and an explicit method is refused there:
        :func:`~lazyveh_ctrl.core.integrate.solve_ivp_options`).
    outputs : sequence of str, optional
        Outputs to keep (names of :data:`lazyveh_ctrl.core.conventions.PATH_OUTPUTS`).
        Default: all outputs, the states and the inputs. With ``outputs``
        the result is light: those outputs only, no states and no inputs.
        Use it for large batches (see the module docstring).
    max_bytes : int or None
        Refuse a result larger than this [bytes], before allocating it
        (default :data:`lazyveh_ctrl.errors.MAX_BYTES`, 1 GiB, the one memory
        rule :func:`~lazyveh_ctrl.errors.check_memory`); None for no limit.
    kernel : {'numpy', 'numba'}
        The fast engine's kernel (:mod:`lazyveh_ctrl.core.accel`): ``'numba'``
        (the ``[fast]`` extra) runs a varying speed on the compiled twin of the
        numpy kernel (the default and the reference), which agrees with it to
        about 1e-14 relative (:func:`~lazyveh_ctrl.core.integrate.simulate_path`).
        Only engine ``'fast'`` has one.

    Returns
    -------
    control.TimeResponseData
        Inputs ``v_x, delta``; states ``v_y, r, X, Y, psi``; outputs the
        states and ``beta, a_y, kappa, x_0, y_0, X_0, Y_0`` (see
        :func:`lazyveh_ctrl.path_model`), or the ``outputs`` asked for. A
        batch gives multi-trace data with arrays shaped (signal, trace,
        time); ``resp.outputs["a_y"]`` etc. select by name. A saturating
        car's ``a_y`` is its tire law's (eq. 1.10), its initial state the
        nonlinear steady state (:func:`lazyveh_ctrl.nonlinear_steady_state`)
        unless the maneuver gives ``x0``; with load transfer its axles are
        loaded by :meth:`~lazyveh_ctrl.maneuvers.Maneuver.acceleration`
        (:func:`~lazyveh_ctrl.nonlinear.simulate_nonlinear` also returns
        that ``a_x`` as an input).

    Raises
    ------
    ManeuverError
        Bad ``timepts``.
    OptionError
        Unknown engine, kernel or signal name, ``engine='fast'`` for a car with
        a saturating tire, or ``kernel='numba'`` for another engine.
    KernelUnavailableError
        ``kernel='numba'`` without numba (``pip install "lazyveh-ctrl[fast]"``).
    ResultSizeError
        The result would exceed ``max_bytes``.
    NoSteadyStateError, CriticalSpeedError
        A saturating car without a steady state to start from (give the
        maneuver an ``x0``).
    DivergenceError
        ``|v_y|`` or ``|r|`` passed
        :data:`~lazyveh_ctrl.core.integrate.DIVERGENCE_BOUND` (1e3 m/s,
        rad/s). The message names the signal, the trace and the time, and
        the cause (:func:`lazyveh_ctrl.plant.divergence_cause`): near or
        above the critical speed, or a stable car driven beyond the model's
        range by its inputs.
    ValueError
        Batch lengths that do not match.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle, maneuvers
    >>> from lazyveh_ctrl.tires import Tire
    >>> car = Vehicle.from_preset("chapter")
    >>> ramp = maneuvers.chapter_steer_ramp(car)
    >>> resp = simulate(car, ramp)
    >>> resp.outputs["a_y"].shape == resp.time.shape
    True
    >>> wet = simulate(car.replace(tire=Tire("fiala", mu=0.5)), ramp)
    >>> wet.output_labels == resp.output_labels, wet.title
    (True, 'simulate (dop853, fiala tire)')
    """
    if engine is not None:
        check_option("engine", engine, ENGINES)
    check_kernel(kernel)
    keep = _output_indices(outputs)
    cars, car_batch = _as_list(vehicle, Vehicle, "vehicle")
    mans, man_batch = _as_list(maneuver, Maneuver, "maneuver")
    n = max(len(cars), len(mans))
    if len(cars) not in (1, n) or len(mans) not in (1, n):
        raise OptionError(f"vehicle and maneuver batches must have equal length or length 1, "
                          f"got {len(cars)} and {len(mans)}")
    cars = cars * (n // len(cars))
    mans = mans * (n // len(mans))
    saturating = [is_saturating(c) for c in cars]
    if engine == "fast" and any(saturating):
        model = cars[saturating.index(True)].tire.model
        raise OptionError(
            f"engine 'fast' is the linear tire's kernel (eq. 1.14) and the vehicle's tire is "
            f"{model}; use engine 'scipy' or 'control', or leave engine unset (the default: "
            "dop853 or, where stiff, scipy for a saturating tire)", argument="engine",
            mentions=("engine",))
    t = time_grid(mans) if timepts is None else check_time_grid(timepts)
    light = keep is not None
    n_arrays = len(keep) if light else len(PATH_OUTPUTS) + len(PATH_STATES) + 2
    if max_bytes is not None:
        check_memory("the result", 8 * n * t.size * n_arrays,
                     f"{n} traces x {t.size} samples x {n_arrays} signals",
                     max_bytes=max_bytes, argument="max_bytes",
                     hint="keep fewer outputs (outputs=['a_y']), raise max_bytes, or use "
                          "sweep('simulate', ...) for metrics without time series")
    kept = keep if light else list(range(len(PATH_OUTPUTS)))
    v_x, delta = _inputs(mans, t)
    labels = labels_of(cars, mans)
    linear = [i for i in range(n) if not saturating[i]]
    if kernel != DEFAULT_KERNEL and (len(linear) < n or (engine or "fast") != "fast"):
        why = (f"the vehicle's tire is {cars[saturating.index(True)].tire.model}"
               if len(linear) < n else f"got engine {engine!r}")
        raise OptionError(f"kernel={kernel!r} is a kernel of engine 'fast' (the linear "
                          f"tire's); {why}",
                          argument="kernel", mentions=("engine",))
    if len(linear) == n:
        engine = engine or default_engine(cars[0])
        outputs, states = _simulate_linear(cars, mans, t, v_x, delta, labels, engine,
                                           solve_ivp_kwargs, kept, light, kernel)
        title = f"simulate ({engine}{'' if kernel == DEFAULT_KERNEL else ', ' + kernel})"
    else:
        outputs = np.empty((len(kept), n, t.size))
        states = None if light else np.empty((len(PATH_STATES), n, t.size))
        if linear:
            sub = (_rows(v_x, linear), _rows(delta, linear))
            out_l, states_l = _simulate_linear(
                [cars[i] for i in linear], [mans[i] for i in linear], t, *sub,
                [labels[i] for i in linear], engine or default_engine(cars[linear[0]]),
                solve_ivp_kwargs, kept, light)
            outputs[:, linear] = out_l
            if states is not None:
                states[:, linear] = states_l
        groups: dict = {}
        for i in range(n):
            if saturating[i]:
                groups.setdefault(id(cars[i]), []).append(i)
        used = set()
        for idx in groups.values():
            # one car's maneuvers in one call (simulate_nonlinear)
            group = [mans[i] for i in idx]
            chosen = engine or default_engine(cars[idx[0]], group, solve_ivp_kwargs)
            used.add(chosen)
            resp = simulate_nonlinear(cars[idx[0]], group, timepts=t, engine=chosen,
                                      solve_ivp_kwargs=solve_ivp_kwargs,
                                      outputs=[PATH_OUTPUTS[k] for k in kept])
            outputs[:, idx] = resp.outputs
            if states is not None:
                states[:, idx] = resp.states
        models = sorted({c.tire.model for c, s in zip(cars, saturating, strict=True) if s})
        names = " and ".join(sorted(used))
        title = (f"simulate ({names}, {', '.join(models)} tire)" if not linear
                 else f"simulate ({engine or 'fast and ' + names}, linear and "
                      f"{', '.join(models)} tires)")
    multi = car_batch or man_batch
    inputs = None if light else np.stack([v_x, delta])
    if not multi:
        outputs = outputs[:, 0]
        states = None if states is None else states[:, 0]
        inputs = None if inputs is None else inputs[:, 0]
    import control as ct

    return ct.TimeResponseData(
        t, outputs, states, inputs, issiso=False,
        output_labels=[PATH_OUTPUTS[i] for i in kept],
        state_labels=None if light else list(PATH_STATES),
        input_labels=None if light else ["v_x", "delta"], title=title,
        sysname=labels[0] if not multi else "batch", multi_trace=multi,
        trace_labels=labels if multi else None, plot_inputs=not light)


def _rows(a: np.ndarray, idx: list[int]) -> np.ndarray:
    """Rows ``idx`` of sampled inputs; one shared history stays shared (a zero stride)."""
    if a.strides[0] == 0:
        return np.broadcast_to(a[0], (len(idx),) + a.shape[1:])
    return a[idx]


def _simulate_linear(cars, mans, t, v_x, delta, labels, engine, solve_ivp_kwargs, kept,
                     light, kernel=DEFAULT_KERNEL):
    """Outputs (kept, n, n_t) and states (5, n, n_t) or None of linear-tire cars.

    A run that passes the divergence bound raises with its cause
    (:func:`lazyveh_ctrl.plant.explain_divergence`).
    """
    try:
        return _simulate_linear_traces(cars, mans, t, v_x, delta, labels, engine,
                                       solve_ivp_kwargs, kept, light, kernel)
    except DivergenceError as exc:
        raise explain_divergence(exc, cars, labels, t, v_x) from None


def _simulate_linear_traces(cars, mans, t, v_x, delta, labels, engine, solve_ivp_kwargs, kept,
                            light, kernel=DEFAULT_KERNEL):
    n = len(cars)
    params = np.array([c.params for c in cars])
    x0 = _initial_states(cars, mans, params)
    step = CHUNK_TRACES if engine == "fast" else 1
    if n > step:
        outputs = np.empty((len(kept), n, t.size))
        states = None if light else np.empty((len(PATH_STATES), n, t.size))
    for lo in range(0, n, step):
        sl = slice(lo, min(lo + step, n))
        if engine == "fast":
            # One shared maneuver: 1-D inputs take the kernel's faster shared path.
            shared = v_x.strides[0] == 0 and delta.strides[0] == 0
            with np.errstate(over="ignore", invalid="ignore"):  # checked just below
                chunk = simulate_path(params[sl], t, v_x[0] if shared else v_x[sl],
                                      delta[0] if shared else delta[sl], x0[sl], kernel=kernel)
            _check_divergence(t, chunk, sl.start, labels)
        else:
            runner = _run_control if engine == "control" else _run_scipy
            chunk = np.array([runner(cars[i], t, v_x[i], delta[i], x0[i],
                                     *solve_ivp_options(solve_ivp_kwargs, params[i], v_x[i],
                                                        t[-1] - t[0]), labels[i])
                              for i in range(sl.start, sl.stop)])
        chunk = np.moveaxis(chunk, 1, 0)                                  # (5, k, n_t)
        chunk_outputs = path_outputs(params[sl, None, :], v_x[sl], delta[sl], chunk,
                                     [PATH_OUTPUTS[i] for i in kept])
        if n <= step:  # one chunk: its arrays are the result (no copies)
            return chunk_outputs, None if light else np.ascontiguousarray(chunk)
        outputs[:, sl] = chunk_outputs
        if states is not None:
            states[:, sl] = chunk
    return outputs, states


def _output_indices(outputs) -> list[int] | None:
    """Indices in :data:`PATH_OUTPUTS` of the outputs asked for (None: all)."""
    if outputs is None:
        return None
    names = [outputs] if isinstance(outputs, str) else list(outputs)
    if not names:
        raise OptionError(f"outputs must name at least one of {', '.join(PATH_OUTPUTS)}")
    for name in names:
        check_option("outputs", name, PATH_OUTPUTS)
    return [PATH_OUTPUTS.index(name) for name in dict.fromkeys(names)]


def _inputs(mans: list[Maneuver], t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sampled inputs, shape (n, n_t); one evaluation per distinct maneuver."""
    first = {}
    for m in mans:
        first.setdefault(id(m), m)
    if len(first) == 1:
        v, d = mans[0].inputs(t)
        return (np.broadcast_to(v, (len(mans), t.size)),
                np.broadcast_to(d, (len(mans), t.size)))
    cache = {key: m.inputs(t) for key, m in first.items()}
    return (np.array([cache[id(m)][0] for m in mans]),
            np.array([cache[id(m)][1] for m in mans]))


def _initial_states(cars, mans, params: np.ndarray) -> np.ndarray:
    """Initial states; the steady-state defaults of a batch in one vectorised call."""
    x0 = np.zeros((len(mans), 5))
    default = np.array([m.x0 is None for m in mans])
    for i in np.nonzero(~default)[0]:
        x0[i] = mans[i].x0
    if default.any():
        v0 = np.array([m.v_x[0] for m in mans])[default]
        d0 = np.array([m.delta[0] for m in mans])[default]
        rows = np.flatnonzero(default)
        check_below_critical(v0, critical_speeds(params[default]), why=DEFAULT_START_NEEDS,
                             who=lambda i: f"vehicle {cars[rows[i]].name or '(unnamed)'}")
        # the cars are Vehicles (fields in range) and the speeds a Maneuver's: the closed
        # form itself (steady_state_gains_batch's, without its checks of raw arrays)
        s = derived.steady_state(*params[default].T, v0)
        x0[default, 0] = s[:, 0] * d0
        x0[default, 1] = s[:, 1] * d0
    return x0


def labels_of(cars, mans) -> list[str]:
    """Trace labels ``"vehicle: maneuver"`` of a batch."""
    return [f"{c.name or 'vehicle'}: {m.name or 'maneuver'}"
            for c, m in zip(cars, mans, strict=True)]


def _check_divergence(t, states, first: int, labels) -> None:
    """DivergenceError at the first sample where a trace passes the bound."""
    lateral = np.abs(states[:, :2, :])
    bad = ~(lateral <= DIVERGENCE_BOUND)  # nan and inf too
    if not bad.any():
        return
    hit = bad.any(axis=1)                                              # (k, n_t)
    k_first = np.where(hit.any(axis=1), hit.argmax(axis=1), t.size)
    i = int(np.argmin(k_first))
    k = int(k_first[i])
    raise divergence_error(labels[first + i], float(t[k]), states[i, :2, k])


def _run_control(car, t, v_x, delta, x0, method, kwargs, label="vehicle"):
    import control as ct

    resp = ct.input_output_response(path_model(car), t, np.vstack([v_x, delta]), x0,
                                    solve_ivp_method=method,
                                    solve_ivp_kwargs=dict(kwargs, events=diverged))
    if not resp.success:
        raise RuntimeError(f"python-control integration failed: {resp.message}")
    if resp.time.size < t.size:  # the divergence event ended the run
        raise divergence_error(label, float(resp.time[-1]),
                                resp.states[:2, -1])
    return resp.states


def _rhs_factory(car):
    params = car.params

    def rhs(time, x, tk, vk, dk):
        v = np.interp(time, tk, vk)
        d = np.interp(time, tk, dk)
        a, b = state_matrices(params, v)
        v_y, r, _, _, psi = x
        c, s = np.cos(psi), np.sin(psi)
        return [a[0, 0] * v_y + a[0, 1] * r + b[0] * d, a[1, 0] * v_y + a[1, 1] * r + b[1] * d,
                v * c - v_y * s, v * s + v_y * c, r]

    return rhs


def _run_scipy(car, t, v_x, delta, x0, method, kwargs, label="vehicle"):
    return solve_ivp_pieces(_rhs_factory(car), t, input_kinks(t, v_x, delta), x0,
                            lambda a, b: (t[a:b + 1], v_x[a:b + 1], delta[a:b + 1]),
                            on_event=lambda time, x: divergence_error(label, time, x),
                            method=method, **kwargs)
