"""Figures of the steady-state surface maps and the ICR map (Figs. 1.13-1.22).

Steer angles are in radians in every argument and shown in degrees on the
axes. Each function takes ``ax=None`` and returns a
:class:`~lazyveh_ctrl.plotting.base.PlotResult`; none calls ``show()``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np

from ..core.conventions import OUTPUT_UNITS
from ..errors import OperatingPointError
from ..maps import ICRMap, SteadyStateMap, tangent_point_curve
from ..vehicle import Vehicle
from .base import PlotResult, axes_grid, new_axes

__all__ = ["plot_icr_map", "plot_surface_map", "plot_tangent_point"]

_LABELS = {"v_y": "v_y", "r": "r", "beta": r"\beta", "a_y": "a_y", "kappa": r"\kappa"}


def _unpack(item, names: Sequence[str]) -> tuple[list[np.ndarray], dict]:
    """Split a trajectory given as a dict or a tuple ``(*arrays, label, color)``."""
    if isinstance(item, Mapping):
        arrays = [np.asarray(item[n], dtype=float) for n in names]
        style = {k: item[k] for k in ("label", "color") if k in item}
    else:
        item = tuple(item)
        arrays = [np.asarray(a, dtype=float) for a in item[:len(names)]]
        style = dict(zip(("label", "color"), item[len(names):], strict=False))
    return arrays, style


def plot_surface_map(result: SteadyStateMap, output: str, ax=None,
                     trajectories: Iterable | None = None) -> PlotResult:
    """3-D steady-state surface of one output over (v_x, delta), Figs. 1.13-1.16.

    Parameters
    ----------
    result : SteadyStateMap
        From :func:`lazyveh_ctrl.maps.steady_state_map` on a 2-D grid.
    output : str
        ``'v_y', 'r', 'beta', 'a_y'`` or ``'kappa'``.
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D, optional
        3-D axes to draw on; a new figure is made if None.
    trajectories : iterable, optional
        Transient responses drawn over the surface, each a dict with keys
        ``v_x`` [m/s], ``delta`` [rad], ``value`` [output unit] (arrays over
        time) and optional ``label``, ``color``, or a tuple
        ``(v_x, delta, value[, label[, color]])``.

    Returns
    -------
    PlotResult
        Artists ``'surface'`` and ``'trajectories'``.
    """
    z = result.surface(output)
    if ax is None:
        ax = plt.figure().add_subplot(projection="3d")
    else:
        _, ax = new_axes(ax)
        if not hasattr(ax, "plot_surface"):
            raise TypeError("ax must be a 3-D axes (projection='3d')")
    surface = ax.plot_surface(result.V, np.degrees(result.DELTA), z, cmap="viridis",
                              alpha=0.6, linewidth=0)
    lines = []
    for item in trajectories or ():
        (v, d, value), style = _unpack(item, ("v_x", "delta", "value"))
        lines.extend(ax.plot(v, np.degrees(d), value, linewidth=2, **style))
    ax.set_xlabel(r"$v_x$ [m/s]")
    ax.set_ylabel(r"$\delta$ [deg]")
    ax.set_zlabel(f"${_LABELS[output]}$ [{OUTPUT_UNITS[output]}]")
    if any(line.get_label() and not line.get_label().startswith("_") for line in lines):
        ax.legend()
    return PlotResult(ax.figure, ax, {"surface": [surface], "trajectories": lines})


def _split_by_sign(values: np.ndarray) -> list[np.ndarray]:
    # A constant-speed line through delta = 0 jumps through infinity; draw each side apart.
    return [mask for mask in (values > 0, values < 0) if np.count_nonzero(mask) > 0]


def plot_icr_map(result: ICRMap, ax=None, paths: Iterable | None = None) -> PlotResult:
    """Plot the ICR map (Fig. 1.17) with optional transient ICR paths (Figs. 1.19-1.22).

    As in the chapter, ``y_0`` is on the horizontal axis and ``x_0`` on the
    vertical one, so constant-speed lines (black) are nearly horizontal;
    constant-steer lines are green.

    Parameters
    ----------
    result : ICRMap
        From :func:`lazyveh_ctrl.maps.icr_map` on a 1-D x 1-D grid (axis 0
        speed, axis 1 steer).
    ax : matplotlib.axes.Axes or array of two Axes, optional
        Axes to draw on (the map; with paths, a zoomed inset shows them at
        their own scale), or the map's and the zoom's side by side; a new
        figure is made if None (with paths: map and zoom panels).
    paths : iterable, optional
        Transient ICR paths, each a dict with keys ``x_0``, ``y_0`` [m] and
        optional ``label``, ``color``, or a tuple ``(x_0, y_0[, label[, color]])``.

    Returns
    -------
    PlotResult
        ``axes`` is ``[[map]]`` or ``[[map, zoom]]``. Artists
        ``'constant_speed'``, ``'constant_steer'``, ``'paths'``,
        ``'labels'`` (speeds and steer angles), ``'zoom'`` (the axes
        that shows the paths at their own scale, when there are paths) and
        ``'zoom_box'`` (its box on the map and the lines to it).

    Raises
    ------
    OperatingPointError
        If the map has no speed or no steer angle, or no finite point.
    """
    shape = np.shape(np.atleast_2d(result.y_0))
    if 0 in shape or not np.isfinite(result.y_0).any():
        raise OperatingPointError(
            f"the ICR map has no point to plot: {shape[0]} speeds x {shape[1]} steer angles"
            + ("" if 0 in shape else ", none finite"))
    zoom = None
    if ax is None and paths:
        # The transient ICR paths are small at map scale: a second panel shows them.
        fig, grid = axes_grid(None, (1, 2), figsize=(12, 5), layout="constrained",
                              width_ratios=(3, 2))
    elif ax is None:
        fig, grid = axes_grid(None, (1, 1), figsize=(7, 5), layout="constrained")
    else:
        grid = np.atleast_1d(np.asarray(ax, dtype=object))
        fig, grid = axes_grid(grid, (1, min(grid.size, 2)))
    ax = grid[0, 0]
    if grid.size == 2:
        zoom = grid[0, 1]
    x_0, y_0 = np.atleast_2d(result.x_0), np.atleast_2d(result.y_0)
    V, DELTA = np.atleast_2d(result.V), np.atleast_2d(result.DELTA)
    speed_lines, steer_lines, labels = [], [], []

    def draw_map(target):
        speeds, steers = [], []
        for i in range(x_0.shape[0]):
            for mask in _split_by_sign(DELTA[i]):
                speeds.extend(target.plot(y_0[i, mask], x_0[i, mask], color="black", lw=1,
                                          label="_"))
        for j in range(x_0.shape[1]):
            steers.extend(target.plot(y_0[:, j], x_0[:, j], color="green", lw=1, label="_"))
        return speeds, steers

    speed_lines, steer_lines = draw_map(ax)
    # Speed labels at the open (small-steer) end of each line, steer labels at the
    # top (fastest) end of each constant-steer line: away from the crowded corner.
    k_far = int(np.argmax(np.abs(y_0[0])))
    for i in range(x_0.shape[0]):
        labels.append(ax.annotate(f"{V[i, 0]:g} m/s", (y_0[i, k_far], x_0[i, k_far]),
                                  fontsize=7, textcoords="offset points", xytext=(4, -3)))
    top = int(np.argmax(V[:, 0]))
    # Steer labels from the open end inwards, each at least 6 % of the width apart.
    spacing = 0.06 * np.ptp(y_0[np.isfinite(y_0)])
    placed: list[float] = []
    for j in np.argsort(-np.abs(y_0[top])):
        here = y_0[top, j]
        if np.isfinite(here) and all(abs(here - q) >= spacing for q in placed):
            placed.append(here)
            labels.append(ax.annotate(f"{np.degrees(DELTA[top, j]):.2g}°", (here, x_0[top, j]),
                                      fontsize=7, color="green", textcoords="offset points",
                                      xytext=(0, 4), ha="center"))
    if speed_lines:
        speed_lines[0].set_label(r"constant $v_x$")
    if steer_lines:
        steer_lines[0].set_label(r"constant $\delta$ (label: $\delta$)")
    path_lines, indicator = [], []
    items = [_unpack(item, ("x_0", "y_0")) for item in paths or ()]
    for (px, py), style in items:
        path_lines.extend(ax.plot(py, px, lw=2, **style))
    if items:
        px = np.concatenate([np.asarray(a[0][0], dtype=float) for a in items])
        py = np.concatenate([np.asarray(a[0][1], dtype=float) for a in items])
        ok = np.isfinite(px) & np.isfinite(py)
        if ok.any():
            if zoom is None:  # one axes given: a zoomed inset instead of a panel
                zoom = ax.inset_axes([0.58, 0.06, 0.4, 0.4])
                zoom.tick_params(labelsize=6)
            draw_map(zoom)
            for (qx, qy), style in items:
                zoom.plot(qy, qx, lw=2, **{k: v for k, v in style.items() if k != "label"})
            pad_x = 0.15 * max(np.ptp(py[ok]), 1.0)
            pad_y = 0.15 * max(np.ptp(px[ok]), 0.05)
            # The zoomed box stays inside the map: a box past its edge would draw
            # the lines to the zoom above the axes, across the titles.
            (x_lo, x_hi), (y_lo, y_hi) = ax.get_xlim(), ax.get_ylim()
            zoom.set_xlim(max(py[ok].min() - pad_x, x_lo), min(py[ok].max() + pad_x, x_hi))
            zoom.set_ylim(max(px[ok].min() - pad_y, y_lo), min(px[ok].max() + pad_y, y_hi))
            zoom.set_title("transient ICR paths (zoom)", fontsize="small")
            zoom.set_xlabel(r"$y_0$ [m]")
            zoom.set_ylabel(r"$x_0$ [m]")
            indicator.append(ax.indicate_inset_zoom(zoom, edgecolor="0.4"))
    ax.set_xlabel(r"$y_0$ [m]")
    ax.set_ylabel(r"$x_0$ [m]")
    ax.set_title(r"ICR map, $\delta$ = "
                 f"{np.degrees(DELTA.min()):.3g} to {np.degrees(DELTA.max()):.3g} deg")
    ax.legend(fontsize=8, loc="lower right")
    return PlotResult(fig, grid, {
        "constant_speed": speed_lines, "constant_steer": steer_lines, "paths": path_lines,
        "labels": labels, "zoom": [zoom] if zoom is not None and items else [],
        "zoom_box": indicator})


def plot_tangent_point(vehicle: Vehicle, v_x, ax=None) -> PlotResult:
    """Tangent point x_0 against speed (Fig. 1.18).

    Marks the rear axle ``-a2``, the mass centre (x = 0) and the tangent
    speed, where the tangent point passes the mass centre.

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    v_x : array_like
        Speeds [m/s], > 0 and below any critical speed.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure is made if None.

    Returns
    -------
    PlotResult
        Artists ``'curve'``, ``'rear_axle'``, ``'cg'`` and ``'tangent_speed'``
        (empty if the vehicle has no tangent speed).
    """
    curve = tangent_point_curve(vehicle, v_x)
    fig, ax = new_axes(ax)
    line = ax.plot(curve.v_x, curve.x_0, color="C0", label="tangent point")
    rear = [ax.axhline(curve.rear_axle, color="gray", ls="--",
                       label=f"rear axle $-a_2$ = {curve.rear_axle:g} m")]
    cg = [ax.axhline(0.0, color="black", ls=":", label="mass centre")]
    marker = []
    if curve.tangent_speed is not None and curve.v_x.min() <= curve.tangent_speed \
            <= curve.v_x.max():
        marker = ax.plot([curve.tangent_speed], [0.0], "o", color="C3",
                         label=f"tangent speed {curve.tangent_speed:.3g} m/s")
    ax.set_xlabel(r"$v_x$ [m/s]")
    ax.set_ylabel(r"tangent point $x_0$ [m]")
    ax.legend(fontsize=8)
    return PlotResult(fig, ax, {
        "curve": line, "rear_axle": rear, "cg": cg, "tangent_speed": marker})
