r"""Robustness studies: parameter grids and seeded Monte Carlo over many cars.

:func:`sweep` varies the physical fields of a nominal :class:`Vehicle` over a
full-factorial grid or a seeded Monte Carlo spread, runs a study on every
varied car, and returns a table of metrics (:class:`SweepResult`).

Studies
-------
``"follow"``
    :func:`lazyveh_ctrl.follow_road` with the varied cars as the plant and
    the nominal car as the controller's model (model mismatch). The
    closed-loop case (``feedback="lqr"``, the fast engine, ``s_source=
    "time"``) runs through a vectorised kernel of this module, the same RK4
    scheme and grid as :func:`lazyveh_ctrl.core.closedloop.simulate_closed_loop`
    written in road-frame error coordinates, with the metrics accumulated
    on the fly (no time series are kept, so memory does not grow with the
    number of cars). The model is the same nonlinear one: the cosine and sine
    of the heading error are carried as two more states (their exact
    derivatives), so the RK4 stages need no trigonometry; the cross-track
    error is exact in closed form on lines and arcs, by Newton steps on the
    local clothoid, and by :func:`lazyveh_ctrl.core.geometry.project_near`
    near joins. Every other case, and every car whose along-track error
    leaves the range where the kernel's local road expansion holds, runs
    through the batch mode of :func:`lazyveh_ctrl.follow_road`.
``"simulate"``
    :func:`lazyveh_ctrl.simulate` of one maneuver on all cars at once.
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
chunk size.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Mapping
from concurrent.futures import Executor

import numpy as np

from .core.conventions import PARAMETER_UNITS
from .errors import SweepDefinitionError
from .vehicle import Vehicle

__all__ = ["FOLLOW_METRICS", "SIMULATE_METRICS", "SweepDefinitionError", "SweepResult",
           "sweep"]

#: Metrics of the ``"follow"`` study (SI units: m, m, rad, rad, rad/s, m/s^2).
FOLLOW_METRICS = ("max_cross_track_error", "rms_cross_track_error", "final_heading_error",
                  "max_steer", "max_steer_rate", "max_lateral_acceleration")
#: Metrics of the ``"simulate"`` study (SI units).
SIMULATE_METRICS = ("max_lateral_acceleration", "max_yaw_rate", "max_side_slip",
                    "final_X", "final_Y", "final_psi", "max_qss_error_a_y",
                    "max_qss_error_r")
_STUDIES = ("follow", "simulate")
_BACKENDS = ("auto", "kernel", "follow_road")
_DEFAULT_CHUNK = 2500
#: Largest along-track error [m] for which the kernel's local road expansion
#: (Taylor series of the clothoid about :math:`s = v_x t`) is used; beyond it
#: the car is run again through :func:`lazyveh_ctrl.follow_road`.
KERNEL_MAX_ALONG_TRACK = 2.0
_JOIN_MARGIN = 0.05  # m: rows whose foot point may cross a road join are projected exactly


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """Table of a sweep: one record per car (see :func:`sweep`).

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
    """

    records: list
    parameters: tuple
    metrics: tuple
    seed: int | None
    summary: dict

    def __len__(self) -> int:
        return len(self.records)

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


def _grid_values(grid) -> tuple[list[str], np.ndarray]:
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
    return fields, np.array(list(itertools.product(*axes)), dtype=float)


def _spread_values(vehicle, spread, n, seed) -> tuple[list[str], np.ndarray]:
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
    u = np.random.default_rng(seed).uniform(-1.0, 1.0, size=(int(n), len(fields)))
    nominal = np.array([getattr(vehicle, f) for f in fields])
    return fields, nominal * (1.0 + np.array(widths) * u)


def _cars(vehicle: Vehicle, fields, values) -> list[Vehicle]:
    name = vehicle.name or "vehicle"
    return [vehicle.replace(name=f"{name} #{i}", **dict(zip(fields, map(float, row),
                                                               strict=True)))
            for i, row in enumerate(values)]


# -- the follow study -----------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class _FollowSetup:
    """Everything a chunk of the follow kernel needs that the nominal car fixes."""

    v: float
    t: np.ndarray
    gain: np.ndarray
    k_stage: np.ndarray
    c_stage: np.ndarray
    h: np.ndarray
    substeps: int
    heading: str
    kappa0: float
    # road at the output samples s_ref = v t: curvature, curvature rate of the piece
    k_out: np.ndarray
    c_out: np.ndarray
    x_out: np.ndarray
    y_out: np.ndarray
    th_out: np.ndarray
    join_gap: np.ndarray  # signed distance to the nearest join [m] (inf without joins)
    pieces: object


_FOLLOW_KWARGS = {"law", "feedback", "engine", "check", "dt", "lag", "s_source",
                  "initial_heading", "design", "limits", "a_y_max", "delta_max",
                  "delta_rate_max", "substeps", "solve_ivp_kwargs"}


def _follow_options(study_kwargs):
    kw = dict(study_kwargs)
    missing = [k for k in ("road", "v_x") if k not in kw]
    if missing:
        raise TypeError(f"sweep('follow', ...) needs the keyword argument(s) {missing}")
    road, v_x = kw.pop("road"), kw.pop("v_x")
    unknown = set(kw) - _FOLLOW_KWARGS
    if unknown:
        raise TypeError(f"unknown keyword argument(s) for sweep('follow'): {sorted(unknown)}")
    return road, v_x, kw


def _kernel_applies(kw) -> bool:
    return (kw.get("feedback") == "lqr" and kw.get("engine", "fast") == "fast"
            and kw.get("s_source", "time") == "time")


def _follow_setup(vehicle, road, v_x, kw) -> _FollowSetup:
    from . import feasibility, follow, steering
    from .core.model import LINEAR_TIRE_A_Y
    from .plant import check_speed

    law = kw.get("law", "static")
    if law not in steering.LAWS:
        raise ValueError(f"law must be one of {', '.join(steering.LAWS)}, got {law!r}")
    heading = kw.get("initial_heading", "course")
    if heading not in ("course", "body"):
        raise ValueError(f"initial_heading must be 'course' or 'body', got {heading!r}")
    v = check_speed(v_x, single=True)
    report = feasibility.check_feasibility(
        vehicle, road, v, a_y_max=kw.get("a_y_max", LINEAR_TIRE_A_Y),
        delta_max=kw.get("delta_max", feasibility.DELTA_MAX),
        delta_rate_max=kw.get("delta_rate_max", feasibility.DELTA_RATE_MAX))
    if kw.get("check", True) and not report.feasible:
        from .errors import InfeasibleRoadError

        raise InfeasibleRoadError(
            f"road {road.name!r} is infeasible at v_x = {v:g} m/s for vehicle "
            f"{vehicle.name or '(unnamed)'}: " + "; ".join(report.warnings)
            + " (pass check=False to simulate anyway)")
    lag = kw.get("lag", "path")
    tau = steering.preview_time(vehicle, v, lag) if law == "preview" else 0.0
    t = follow.road_timepts(road, v, kw.get("dt", 0.01), tau)
    ff = steering.feedforward(vehicle, road, v, t, law, lag=lag)
    design = kw.get("design") or steering.lqr_schedule(vehicle, limits=kw.get("limits"))
    gain = np.asarray(design.gain(v), dtype=float)
    eref = ff.error_reference(vehicle)
    m = kw.get("substeps", 2)
    if isinstance(m, bool) or int(m) != m or m < 1:
        raise ValueError(f"substeps must be an int >= 1, got {m!r}")
    m = int(m)
    # the fine grid of simulate_closed_loop: 2 m points per interval (stage midpoints)
    frac = np.arange(2 * m) / (2 * m)
    tf = np.append((t[:-1, None] + frac * np.diff(t)[:, None]).ravel(), t[-1])
    k_stage = np.asarray(road.curvature(v * tf), dtype=float)
    dff = np.interp(tf, t, ff.delta)
    er = np.array([np.interp(tf, t, row) for row in eref])
    # delta = C_j - K0 e_y - K1 e_y_dot - K2 e_psi - K3 r with every car-independent term in C_j
    c_stage = dff + gain @ er + gain[3] * v * k_stage
    s_out = v * t
    smp = road.evaluate(s_out)
    pieces = road.pieces
    idx = np.clip(np.searchsorted(pieces.s0, s_out, side="right") - 1, 0, pieces.s0.size - 1)
    joins = road.joins
    if joins.size:
        gaps = joins[None, :] - s_out[:, None]
        join_gap = gaps[np.arange(s_out.size), np.argmin(np.abs(gaps), axis=1)]
    else:
        join_gap = np.full(s_out.size, np.inf)
    return _FollowSetup(
        v=v, t=t, gain=gain, k_stage=k_stage, c_stage=c_stage, h=np.diff(tf)[::2] * 2.0,
        substeps=m, heading=heading, kappa0=float(road.curvature(0.0)),
        k_out=np.asarray(smp.kappa, dtype=float), c_out=np.asarray(pieces.rate[idx]),
        x_out=np.asarray(smp.x), y_out=np.asarray(smp.y), th_out=np.asarray(smp.heading),
        join_gap=join_gap, pieces=pieces)


def _local_offset(e_x, e_y, e_psi, kappa, rate):
    r"""Lateral offset and heading error from the road point at :math:`s_{ref} + e_x`.

    The road about :math:`s_{ref}` is :math:`\theta(\sigma) = \kappa\sigma +
    c\sigma^2/2` (exact inside a piece); its position is the Taylor series of
    the Fresnel integrals to fifth order in :math:`\theta`. The offset is
    stationary in :math:`\sigma` at the foot point, so one Newton step from
    :math:`\sigma = e_x` makes it exact to :math:`O(\kappa\,\Delta\sigma^2)`.
    """
    s = e_x
    for _ in range(2):
        th = s * (kappa + 0.5 * rate * s)
        s2 = s * s
        k2 = kappa * kappa
        x = s - s2 * s * (k2 / 6.0 + kappa * rate * s / 8.0 + rate * rate * s2 / 40.0
                          - k2 * k2 * s2 / 120.0)
        y = s2 * (kappa / 2.0 + rate * s / 6.0 - k2 * kappa * s2 / 24.0
                  - k2 * rate * s2 * s / 20.0)
        ct, st = np.cos(th), np.sin(th)
        dx, dy = e_x - x, e_y - y
        f = dx * ct + dy * st
        d = dy * ct - dx * st
        s = s + f / (1.0 - (kappa + rate * s) * d)
    return d, e_psi - th


def _arc_offset(e_x, e_y, kappa):
    r"""Exact lateral offset from a line or an arc of curvature ``kappa`` through the origin.

    The arc of radius :math:`1/\kappa` has its centre at :math:`(0, 1/\kappa)` in the road
    frame, so :math:`d = 1/\kappa - \sqrt{e_x^2 + (1/\kappa - e_y)^2}`, written without
    cancellation (and valid for :math:`\kappa = 0`) as

    .. math:: d = \frac{2 e_y - \kappa (e_x^2 + e_y^2)}
                       {1 + \sqrt{(\kappa e_x)^2 + (1 - \kappa e_y)^2}}.
    """
    ke = kappa * e_x
    q = 1.0 - kappa * e_y
    return (2.0 * e_y - kappa * (e_x * e_x + e_y * e_y)) / (1.0 + np.sqrt(ke * ke + q * q))


def _follow_kernel(setup: _FollowSetup, params: np.ndarray) -> dict:
    """Metrics of a batch of plants under the nominal design (see the module docstring)."""
    from .core import geometry
    from .core.model import state_matrices

    p = np.atleast_2d(params)
    v = setup.v
    a, b = state_matrices(p, v)
    a00, a01, a10, a11 = a[:, 0, 0], a[:, 0, 1], a[:, 1, 0], a[:, 1, 1]
    b0, b1 = b[:, 0], b[:, 1]
    mass, a1, a2, c1, c2 = p[:, 0], p[:, 1], p[:, 2], p[:, 4], p[:, 5]
    ay_vy, ay_r, ay_d = -(c1 + c2) / (mass * v), (a2 * c2 - a1 * c1) / (mass * v), c1 / mass
    g0, g1, g2, g3 = (float(g) for g in setup.gain)
    kst, cst = setup.k_stage, setup.c_stage
    # initial state: the plant's steady state of the initial curvature, on the road
    det = a00 * a11 - a01 * a10
    vy_per = -(a11 * b0 - a01 * b1) / det
    r_per = -(a00 * b1 - a10 * b0) / det
    delta0 = setup.kappa0 * v / r_per
    vy, r = vy_per * delta0, np.full(p.shape[0], v * setup.kappa0)
    ex, ey = np.zeros(p.shape[0]), np.zeros(p.shape[0])
    ep = -np.arctan2(vy, v) if setup.heading == "course" else np.zeros(p.shape[0])

    t = setup.t
    m = setup.substeps
    nb = p.shape[0]
    vks = (v * kst).tolist()
    csts = cst.tolist()
    # State rows: v_y, r, e_y, e_psi, e_x and cos e_psi, sin e_psi carried as states
    # (d/dt (cos, sin) = (-sin, cos) e_psi_dot): the RK4 stages need no trigonometry,
    # and the unit vector is integrated to O(h^5 |e_psi_dot|^5) per step (round-off).
    x = np.empty((7, nb))
    x[0], x[1], x[2], x[3], x[4] = vy, r, ey, ep, ex
    x[5], x[6] = np.cos(ep), np.sin(ep)
    a_col0 = np.stack([a00, a10])  # (2, nb): d(v_y, r)/dt = a_col0 v_y + a_col1 r + b d
    a_col1 = np.stack([a01, a11])
    b_col = np.stack([b0, b1])
    tmp = np.empty(nb)
    tmp2 = np.empty((2, nb))
    dlt = np.empty(nb)

    def rhs(z, j, k):
        # k <- dz/dt at stage j; returns the steer there (a view of a scratch row)
        vk = vks[j]
        vy_, r_, ey_, ep_, ex_, ce, se = z
        np.subtract(r_, vk, out=k[3])  # e_psi_dot
        np.multiply(z[6:4:-1], k[3], out=k[5:7])  # (sin, cos) e_psi_dot
        np.negative(k[5], out=k[5])
        eyd = k[2]
        np.multiply(se, v, out=eyd)
        np.multiply(vy_, ce, out=tmp)
        eyd += tmp
        np.multiply(ex_, vk, out=tmp)
        eyd -= tmp
        exd = k[4]
        np.subtract(ce, 1.0, out=exd)
        exd *= v
        np.multiply(vy_, se, out=tmp)
        exd -= tmp
        np.multiply(ey_, vk, out=tmp)
        exd += tmp
        # d = C_j - K0 e_y - K1 e_y_dot - K2 e_psi - K3 r
        d = dlt
        np.multiply(ey_, -g0, out=d)
        np.multiply(eyd, g1, out=tmp)
        d -= tmp
        np.multiply(ep_, g2, out=tmp)
        d -= tmp
        np.multiply(r_, g3, out=tmp)
        d -= tmp
        d += csts[j]
        np.multiply(a_col0, vy_, out=k[:2])
        np.multiply(a_col1, r_, out=tmp2)
        k[:2] += tmp2
        np.multiply(b_col, d, out=tmp2)
        k[:2] += tmp2
        return d

    def steer(z, j):
        vy_, r_, ey_, ep_, ex_, ce, se = z
        eyd = v * se + vy_ * ce - vks[j] * ex_
        return csts[j] - g0 * ey_ - g1 * eyd - g2 * ep_ - g3 * r_

    max_e = np.zeros(nb)
    sq = np.zeros(nb)
    max_ex = np.zeros(nb)
    d_prev = steer(x, 0)
    max_d, max_rate = np.abs(d_prev), np.zeros(nb)
    max_ay = np.abs(ay_vy * vy + ay_r * r + ay_d * d_prev)

    def offset(n, ex, ey, ep):
        gap = setup.join_gap[n]
        crosses = abs(gap) <= np.max(np.abs(ex)) + _JOIN_MARGIN
        if not crosses and n != t.size - 1:
            if setup.c_out[n] == 0.0:
                return _arc_offset(ex, ey, setup.k_out[n]), None
            return _local_offset(ex, ey, ep, setup.k_out[n], setup.c_out[n])[0], None
        # near a join, and at the end (heading error): project exactly
        c, s = math.cos(setup.th_out[n]), math.sin(setup.th_out[n])
        px = setup.x_out[n] + ex * c - ey * s
        py = setup.y_out[n] + ex * s + ey * c
        s_ref = v * t[n]
        _, d, th = geometry.project_near(setup.pieces, px, py, s_ref + ex, window=1.0)
        return d, geometry.wrap_angle(ep + setup.th_out[n] - th)

    e_prev, _ = offset(0, x[4], x[2], x[3])
    max_e = np.abs(e_prev)
    k1, k2, k3, k4 = (np.empty((7, nb)) for _ in range(4))
    y = np.empty((7, nb))
    for i, h in enumerate(setup.h.tolist()):
        j = 2 * i
        hh = 0.5 * h
        rhs(x, j, k1)
        np.multiply(k1, hh, out=y)
        y += x
        rhs(y, j + 1, k2)
        np.multiply(k2, hh, out=y)
        y += x
        rhs(y, j + 1, k3)
        np.multiply(k3, h, out=y)
        y += x
        rhs(y, j + 2, k4)
        np.add(k2, k3, out=y)
        y *= 2.0
        y += k1
        y += k4
        y *= h / 6.0
        x += y
        if (i + 1) % m == 0:
            n = (i + 1) // m
            dt_n = t[n] - t[n - 1]
            vy, r, ey, ep, ex = x[0], x[1], x[2], x[3], x[4]
            d_n = steer(x, j + 2)
            np.maximum(max_d, np.abs(d_n), out=max_d)
            np.maximum(max_rate, np.abs(d_n - d_prev) / dt_n, out=max_rate)
            np.maximum(max_ay, np.abs(ay_vy * vy + ay_r * r + ay_d * d_n), out=max_ay)
            np.maximum(max_ex, np.abs(ex), out=max_ex)
            e_n, he = offset(n, ex, ey, ep)
            np.maximum(max_e, np.abs(e_n), out=max_e)
            sq += 0.5 * dt_n * (e_prev * e_prev + e_n * e_n)
            d_prev, e_prev = d_n, e_n
    return {"max_cross_track_error": max_e, "rms_cross_track_error": np.sqrt(sq / (t[-1] - t[0])),
            "final_heading_error": he, "max_steer": max_d, "max_steer_rate": max_rate,
            "max_lateral_acceleration": max_ay, "_max_along_track": max_ex}


def _follow_chunk(vehicle, road, v_x, kw, params, setup, backend):
    """Metrics of one chunk of plants: kernel where it applies, else ``follow_road``."""
    from .follow import follow_road

    nb = params.shape[0]
    if backend != "follow_road" and setup is not None:
        out = _follow_kernel(setup, params)
        redo = np.nonzero(out.pop("_max_along_track") > KERNEL_MAX_ALONG_TRACK)[0]
    else:
        out = {k: np.full(nb, np.nan) for k in FOLLOW_METRICS}
        redo = np.arange(nb)
    if redo.size:
        plants = [Vehicle(*params[i]) for i in redo]
        res = follow_road(vehicle, road, v_x, plant=plants, **kw)
        for k in FOLLOW_METRICS:
            out[k][redo] = np.asarray(getattr(res, k), dtype=float)
    return out


# -- the simulate study ---------------------------------------------------------------

def _simulate_chunk(params, maneuver, kw):
    from .core.model import state_matrices
    from .simulation import simulate

    cars = [Vehicle(*row) for row in params]
    resp = simulate(cars, maneuver, **kw)
    t = resp.time
    v_x, delta = maneuver.inputs(t)
    outs = resp.outputs  # (signal, trace, time)
    labels = list(resp.output_labels)
    a_y, r, beta = (outs[labels.index(k)] for k in ("a_y", "r", "beta"))
    # quasi-steady state -A^{-1} B delta at the instantaneous speed (nan at/above critical)
    a, b = state_matrices(params[:, None, :], v_x[None, :])
    det = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        vy_per = np.where(det > 0, -(a[..., 1, 1] * b[..., 0] - a[..., 0, 1] * b[..., 1]) / det,
                          np.nan)
        r_per = np.where(det > 0, -(a[..., 0, 0] * b[..., 1] - a[..., 1, 0] * b[..., 0]) / det,
                         np.nan)
    m, a1, a2, c1, c2 = (params[:, None, k] for k in (0, 1, 2, 4, 5))
    ay_qss = (-(c1 + c2) * vy_per / v_x + (a2 * c2 - a1 * c1) * r_per / v_x + c1) / m * delta
    labels_s = list(resp.state_labels)
    states = resp.states
    return {"max_lateral_acceleration": np.max(np.abs(a_y), axis=-1),
            "max_yaw_rate": np.max(np.abs(r), axis=-1),
            "max_side_slip": np.max(np.abs(beta), axis=-1),
            "final_X": states[labels_s.index("X"), :, -1],
            "final_Y": states[labels_s.index("Y"), :, -1],
            "final_psi": states[labels_s.index("psi"), :, -1],
            "max_qss_error_a_y": np.max(np.abs(a_y - ay_qss), axis=-1),
            "max_qss_error_r": np.max(np.abs(r - r_per * delta), axis=-1)}


# -- driver ---------------------------------------------------------------------------

def _run_chunk(study, vehicle, fields, values, study_kwargs, setup, backend):
    """One chunk: the varied cars' parameter rows -> dict of metric arrays."""
    base = vehicle.params
    params = np.repeat(base[None, :], values.shape[0], axis=0)
    for k, f in enumerate(fields):
        params[:, list(PARAMETER_UNITS).index(f)] = values[:, k]
    if study == "follow":
        road, v_x, kw = _follow_options(study_kwargs)
        return _follow_chunk(vehicle, road, v_x, kw, params, setup, backend)
    if study == "simulate":
        kw = dict(study_kwargs)
        maneuver = kw.pop("maneuver")
        return _simulate_chunk(params, maneuver, kw)
    cars = _cars(vehicle, fields, values)
    got = study(cars, **study_kwargs)
    if isinstance(got, Mapping):
        return {k: np.asarray(v) for k, v in got.items()}
    got = list(got)
    if len(got) != len(cars) or not all(isinstance(g, Mapping) for g in got):
        raise ValueError(f"a study callable must return one mapping of metrics per car "
                         f"({len(cars)}), got {type(got).__name__} of length {len(got)}")
    return {k: np.array([g[k] for g in got]) for k in got[0]}


def sweep(study: str | Callable, vehicle: Vehicle, *, grid: Mapping | None = None,
          spread: Mapping | None = None, n: int | None = None, seed: int | None = None,
          executor: Executor | None = None, chunk_size: int = _DEFAULT_CHUNK,
          backend: str = "auto", **study_kwargs) -> SweepResult:
    r"""Run a study over a parameter grid or a seeded Monte Carlo spread of a car.

    Parameters
    ----------
    study : {'follow', 'simulate'} or callable
        What to run on every varied car (see the module docstring).
    vehicle : Vehicle
        The nominal car: the centre of the spread, the base of the grid, and
        for ``'follow'`` the controller's model.
    grid : dict, optional
        ``{field: values}`` in SI units (:data:`lazyveh_ctrl.vehicle.PARAMETER_UNITS`);
        the full factorial, the last field varying fastest.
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
        For ``'follow'``: ``'auto'`` uses this module's kernel where it
        applies (module docstring); ``'follow_road'`` always runs the batch
        mode of :func:`lazyveh_ctrl.follow_road` (exact, slower).
    **study_kwargs
        ``'follow'``: ``road``, ``v_x`` [m/s] and the keywords of
        :func:`lazyveh_ctrl.follow_road` (``law``, ``feedback``, ...).
        ``'simulate'``: ``maneuver`` (a :class:`lazyveh_ctrl.Maneuver`) and
        the keywords of :func:`lazyveh_ctrl.simulate`. A callable: its own.

    Returns
    -------
    SweepResult
        One record per car: the varied fields and the metrics,
        :data:`FOLLOW_METRICS` [m, m, rad, rad, rad/s, m/s^2] or
        :data:`SIMULATE_METRICS` (``max_qss_error_*`` is the largest gap to
        the quasi-steady state :math:`-A^{-1}B\delta` at the instantaneous
        speed, eq. 1.14).

    Raises
    ------
    SweepDefinitionError
        Unknown study or field, both or neither of ``grid`` and ``spread``,
        a negative or >= 1 spread, ``n < 1``, a bad ``chunk_size``.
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
    if backend not in _BACKENDS:
        raise SweepDefinitionError(f"backend must be one of {', '.join(_BACKENDS)}, "
                                   f"got {backend!r}")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int | np.integer) \
            or chunk_size < 1:
        raise SweepDefinitionError(f"chunk_size must be an int >= 1, got {chunk_size!r}")
    if (grid is None) == (spread is None):
        raise SweepDefinitionError("give exactly one of grid= (full factorial) and spread= "
                                   "(Monte Carlo)")
    if grid is not None:
        if n is not None or seed is not None:
            raise SweepDefinitionError("n and seed apply to spread=, not to grid=")
        fields, values = _grid_values(grid)
    else:
        fields, values = _spread_values(vehicle, spread, n, seed)
    bad = np.nonzero(~np.all(values > 0, axis=1))[0]
    if bad.size:
        raise SweepDefinitionError(f"car {int(bad[0])} has a field <= 0")
    setup = None
    if study == "simulate":
        if "maneuver" not in study_kwargs:
            raise TypeError("sweep('simulate', ...) needs the keyword argument maneuver")
        unknown = set(study_kwargs) - {"maneuver", "timepts", "engine", "solve_ivp_kwargs"}
        if unknown:
            raise TypeError(f"unknown keyword argument(s) for sweep('simulate'): "
                            f"{sorted(unknown)}")
    if study == "follow":
        road, v_x, kw = _follow_options(study_kwargs)
        if backend == "kernel" and not _kernel_applies(kw):
            raise SweepDefinitionError("backend='kernel' needs feedback='lqr', engine='fast' "
                                       "and s_source='time'")
        if backend != "follow_road" and _kernel_applies(kw):
            setup = _follow_setup(vehicle, road, v_x, kw)
    chunks = [values[i:i + chunk_size] for i in range(0, values.shape[0], chunk_size)]
    args = [(study, vehicle, fields, c, study_kwargs, setup, backend) for c in chunks]
    if executor is None:
        parts = [_run_chunk(*a) for a in args]
    else:
        futures = [executor.submit(_run_chunk, *a) for a in args]
        parts = [f.result() for f in futures]
    metrics = tuple(parts[0])
    columns = {k: np.concatenate([np.atleast_1d(p[k]) for p in parts]) for k in metrics}
    records = []
    for i, row in enumerate(values):
        rec = {f: float(x) for f, x in zip(fields, row, strict=True)}
        rec.update({k: float(columns[k][i]) for k in metrics})
        records.append(rec)
    return SweepResult(records=records, parameters=tuple(fields), metrics=metrics,
                       seed=None if grid is not None else seed, summary=_summary(columns))
