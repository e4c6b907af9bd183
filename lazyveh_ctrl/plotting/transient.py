"""Transient against QSS figures (Figs. 1.5-1.12) and the laziness map."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..core.conventions import SIGNAL_UNITS
from ..laziness import LazinessMap, QSSComparison
from ..maneuvers import Maneuver
from .base import PlotResult

__all__ = ["plot_laziness_map", "plot_maneuver_inputs", "plot_qss_comparison"]

_LABELS = {"v_y": r"$v_y$", "r": r"$r$", "a_y": r"$a_y$", "beta": r"$\beta$",
           "kappa": r"$\kappa$", "x_0": r"$x_0$", "y_0": r"$y_0$"}


def plot_maneuver_inputs(maneuver: Maneuver, timepts=None, axes=None) -> PlotResult:
    """Steer and speed inputs of a maneuver against time (Figs. 1.5, 1.9).

    Parameters
    ----------
    maneuver : Maneuver
        The maneuver.
    timepts : array_like, optional
        Times [s]; default the maneuver's 0.01 s grid.
    axes : pair of matplotlib.axes.Axes, optional
        Axes for delta and v_x.

    Returns
    -------
    PlotResult
        ``artists['delta']``, ``artists['v_x']``.
    """
    t = maneuver.timepts() if timepts is None else np.asarray(timepts, dtype=float)
    v, d = maneuver.inputs(t)
    if axes is None:
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(6, 4))
    fig = axes[0].figure
    (ld,) = axes[0].plot(t, np.degrees(d), "r-")
    axes[0].set_ylabel(r"$\delta$ [deg]")
    (lv,) = axes[1].plot(t, v, "b-")
    axes[1].set_ylabel(r"$v_x$ [m/s]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"Inputs: {maneuver.description or maneuver.name}")
    return PlotResult(fig, axes, {"delta": ld, "v_x": lv})


def plot_qss_comparison(comparison: QSSComparison, output: str = "a_y",
                        ax=None) -> PlotResult:
    """QSS against transient response of one signal, with the error.

    The layout of Figs. 1.6-1.8 and 1.10-1.12: QSS and transient on the
    left axis, the error (transient - QSS) on the same axis, dashed.

    Parameters
    ----------
    comparison : QSSComparison
        From :func:`lazyveh_ctrl.compare_qss`.
    output : str
        ``'v_y', 'r', 'a_y', 'beta', 'kappa', 'x_0'`` or ``'y_0'``.
    ax : matplotlib.axes.Axes, optional
        Axes to draw in.

    Returns
    -------
    PlotResult
        ``artists['qss']``, ``artists['transient']``, ``artists['error']``.
    """
    sc = comparison[output]
    t = np.asarray(comparison.transient.time)
    y = np.asarray(comparison.transient.outputs[output])
    q = np.asarray(comparison.qss.outputs[output])
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 3.5))
    fig = ax.figure
    unit = SIGNAL_UNITS[output]
    (lq,) = ax.plot(t, q, "b--", label="QSS")
    (lt,) = ax.plot(t, y, "r-", label="transient")
    (le,) = ax.plot(t, sc.error, "k:", label="error (transient - QSS)")
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"{_LABELS[output]} [{unit}]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    ax.set_title(f"{_LABELS[output]}: max |error| {sc.max_abs_error:.3g} {unit} at "
                 f"t = {sc.t_of_max:.2f} s")
    return PlotResult(fig, ax, {"qss": lq, "transient": lt, "error": le})


def plot_laziness_map(lmap: LazinessMap, axes=None) -> PlotResult:
    """The laziness map: max QSS deviation and deviation time over magnitude x rate.

    Parameters
    ----------
    lmap : LazinessMap
        From :func:`lazyveh_ctrl.laziness_map`.
    axes : pair of matplotlib.axes.Axes, optional
        Axes for the two maps.

    Returns
    -------
    PlotResult
        ``artists['max_error']`` and ``artists['deviation_time']`` (meshes).
    """
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    fig = axes[0].figure
    steer = lmap.kind == "steer"
    mags = np.degrees(lmap.magnitudes) if steer else lmap.magnitudes
    rates = np.degrees(lmap.rates) if steer else lmap.rates
    unit = SIGNAL_UNITS[lmap.output].replace("^2", "$^2$")
    name = _LABELS[lmap.output]
    artists = {}
    panels = ((axes[0], "max_error", f"max |error| [{unit}]",
               f"largest QSS error of {name}"),
              (axes[1], "deviation_time", "deviation time [s]",
               f"time {name} stays off its QSS"))
    for ax, field, label, title in panels:
        data = getattr(lmap, field)
        mesh = ax.imshow(data, origin="lower", aspect="auto", cmap="magma_r")
        fig.colorbar(mesh, ax=ax, label=label, pad=0.02)
        ax.set_title(title, fontsize="medium")
        # Cell numbers in black on light cells and white on dark ones.
        shade = mesh.norm(data)
        for (i, j), val in np.ndenumerate(data):
            ax.text(j, i, f"{val:.3g}", ha="center", va="center", fontsize=8,
                    color="white" if shade[i, j] > 0.55 else "black")
        ax.set_xticks(range(rates.size), [f"{x:.3g}" for x in rates])
        ax.set_yticks(range(mags.size), [f"{x:.3g}" for x in mags])
        ax.set_xlabel("ramp rate " + ("[deg/s]" if steer else "[m/s$^2$]"))
        ax.set_ylabel("ramp magnitude " + ("[deg]" if steer else "[m/s]"))
        artists[field] = mesh
    claims = lmap.claims()
    fig.suptitle(f"Laziness map ({lmap.kind} ramps, {_LABELS[lmap.output]}): "
                 f"smaller rate lazier: {claims['smaller_rate_lazier']}; "
                 f"smaller magnitude shorter: {claims['smaller_magnitude_shorter']}",
                 fontsize="medium")
    return PlotResult(fig, axes, artists)
