"""Transient against QSS figures (Figs. 1.5-1.12) and the laziness map."""

from __future__ import annotations

import textwrap

import numpy as np

from ..core.conventions import SIGNAL_UNITS
from ..laziness import LazinessMap, QSSComparison
from ..maneuvers import Maneuver
from .base import PlotResult, axes_grid

__all__ = ["plot_laziness_map", "plot_maneuver_inputs", "plot_qss_comparison"]

#: Characters of a title line: a description wraps to fit a 6 in wide figure.
_TITLE_CHARS = 64

_LABELS = {"v_y": r"$v_y$", "r": r"$r$", "a_y": r"$a_y$", "beta": r"$\beta$",
           "kappa": r"$\kappa$", "x_0": r"$x_0$", "y_0": r"$y_0$"}


def plot_maneuver_inputs(maneuver: Maneuver, timepts=None, ax=None) -> PlotResult:
    """Steer and speed inputs of a maneuver against time (Figs. 1.5, 1.9).

    Parameters
    ----------
    maneuver : Maneuver
        The maneuver.
    timepts : array_like, optional
        Times [s]; default the maneuver's 0.01 s grid.
    ax : array of two matplotlib.axes.Axes, optional
        Axes for delta and v_x (a column).

    Returns
    -------
    PlotResult
        ``axes`` has shape ``(2, 1)``; ``artists['delta']``, ``artists['v_x']``.
    """
    t = maneuver.timepts() if timepts is None else np.asarray(timepts, dtype=float)
    v, d = maneuver.inputs(t)
    fig, axes = axes_grid(ax, (2, 1), sharex=True, figsize=(6, 4))
    steer_ax, speed_ax = axes[:, 0]
    (ld,) = steer_ax.plot(t, np.degrees(d), "r-")
    steer_ax.set_ylabel(r"$\delta$ [deg]")
    (lv,) = speed_ax.plot(t, v, "b-")
    speed_ax.set_ylabel(r"$v_x$ [m/s]")
    speed_ax.set_xlabel("t [s]")
    for panel in (steer_ax, speed_ax):
        panel.grid(True, alpha=0.3)
    steer_ax.set_title(textwrap.fill(f"Inputs: {maneuver.description or maneuver.name}",
                                     _TITLE_CHARS), fontsize="medium")
    return PlotResult(fig, axes, {"delta": ld, "v_x": lv})


def _qss_title(comparison: QSSComparison) -> str:
    """The maneuver and the car of a comparison; the description wrapped below."""
    car, m = comparison.vehicle, comparison.maneuver
    title = (f"QSS against transient: {m.name or 'maneuver'}, {car.name or 'vehicle'} "
             f"({car.tire.model} tire)")
    return title + "".join(f"\n{line}" for line in textwrap.wrap(m.description, _TITLE_CHARS))


def plot_qss_comparison(comparison: QSSComparison, outputs=("v_y", "r", "a_y"),
                        ax=None) -> PlotResult:
    """QSS against transient response of one output or several, with the error.

    The layout of Figs. 1.6-1.8 and 1.10-1.12: QSS and transient on the
    left axis, the error (transient - QSS) on the same axis, dashed; one
    panel per output. A new figure is titled with the maneuver and the car.

    Parameters
    ----------
    comparison : QSSComparison
        From :func:`lazyveh_ctrl.compare_qss`.
    outputs : str or sequence of str
        ``'v_y', 'r', 'a_y', 'beta', 'kappa', 'x_0'`` or ``'y_0'``, or
        several of them (a panel each, in a column); default the
        chapter's three, ``v_y, r, a_y``.
    ax : matplotlib.axes.Axes or array of Axes, optional
        Axes to draw in, one per output.

    Returns
    -------
    PlotResult
        ``axes`` has shape ``(n_outputs, 1)``; ``artists['qss']``,
        ``artists['transient']``, ``artists['error']`` (one line per
        output each, in order).
    """
    names = [outputs] if isinstance(outputs, str) else list(outputs)
    made = ax is None
    fig, axes = axes_grid(ax, (len(names), 1), sharex=True,
                          figsize=(6.5, 0.9 + 2.6 * len(names)), layout="constrained")
    t = np.asarray(comparison.transient.time)
    art = {"qss": [], "transient": [], "error": []}
    for panel, name in zip(axes[:, 0], names, strict=True):
        sc = comparison[name]
        y = np.asarray(comparison.transient.outputs[name])
        q = np.asarray(comparison.qss.outputs[name])
        unit = SIGNAL_UNITS[name]
        art["qss"] += panel.plot(t, q, "b--", label="QSS")
        art["transient"] += panel.plot(t, y, "r-", label="transient")
        art["error"] += panel.plot(t, sc.error, "k:", label="error (transient - QSS)")
        panel.axhline(0.0, color="0.7", lw=0.6)
        panel.set_ylabel(f"{_LABELS[name]} [{unit}]")
        panel.grid(True, alpha=0.3)
        panel.legend(loc="best", fontsize="small")
        panel.set_title(f"{_LABELS[name]}: max |error| {sc.max_abs_error:.3g} {unit} at "
                        f"t = {sc.t_of_max:.2f} s", fontsize="medium")
    axes[-1, 0].set_xlabel("t [s]")
    if made:
        fig.suptitle(_qss_title(comparison), fontsize="medium")
    return PlotResult(fig, axes, art)


def _claim_words(claims: dict) -> str:
    """The chapter's two claims (:attr:`LazinessMap.claims`) as a sentence each."""
    rate = "is" if claims["smaller_rate_lazier"] else "is not"
    size = "does" if claims["smaller_magnitude_shorter"] else "does not"
    return (f"a smaller rate {rate} lazier at every magnitude; a smaller magnitude {size} "
            "stay off the QSS for a shorter time at every rate")


def plot_laziness_map(lmap: LazinessMap, ax=None) -> PlotResult:
    """The laziness map: max QSS deviation and deviation time over magnitude x rate.

    The title says whether the chapter's two claims (Figs. 1.19-1.22,
    :attr:`~lazyveh_ctrl.laziness.LazinessMap.claims`) hold on the map.

    Parameters
    ----------
    lmap : LazinessMap
        From :func:`lazyveh_ctrl.laziness_map`.
    ax : array of two matplotlib.axes.Axes, optional
        Axes for the two maps (a row).

    Returns
    -------
    PlotResult
        ``axes`` has shape ``(1, 2)``; ``artists['max_error']`` and
        ``artists['deviation_time']`` (the images).
    """
    fig, axes = axes_grid(ax, (1, 2), figsize=(11, 4.2), layout="constrained")
    steer = lmap.kind == "steer"
    mags = np.degrees(lmap.magnitudes) if steer else lmap.magnitudes
    rates = np.degrees(lmap.rates) if steer else lmap.rates
    unit = SIGNAL_UNITS[lmap.output].replace("^2", "$^2$")
    name = _LABELS[lmap.output]
    artists = {}
    panels = ((axes[0, 0], "max_error", f"max |error| [{unit}]",
               f"largest QSS error of {name}"),
              (axes[0, 1], "deviation_time", "deviation time [s]",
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
    fig.suptitle(f"Laziness map ({lmap.kind} ramps, {_LABELS[lmap.output]}):\n"
                 f"{_claim_words(lmap.claims)}", fontsize="medium")
    return PlotResult(fig, axes, artists)
