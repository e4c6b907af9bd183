"""The curves of a proving-ground test (:mod:`lazyveh_ctrl.proving_ground`)."""

from __future__ import annotations

from .base import PlotResult, axes_grid

__all__ = ["plot_proving_ground"]


def plot_proving_ground(result, ax=None) -> PlotResult:
    """Draw a test's curves, one panel per ``Curve.panel``, in their order.

    Parameters
    ----------
    result : ProvingGroundResult
        From a test of :mod:`lazyveh_ctrl.proving_ground`.
    ax : matplotlib.axes.Axes or array of Axes, optional
        One per panel; default a new figure.

    Returns
    -------
    PlotResult
        ``artists[panel]``: the lines of each panel, in order.
    """
    panels = list(dict.fromkeys(c.panel for c in result.curves)) or ["response"]
    fig, axes = axes_grid(ax, (len(panels), 1), figsize=(7.0, 1.6 + 2.2 * len(panels)),
                          layout="constrained")
    art = {p: [] for p in panels}
    for c in result.curves:
        a = axes[panels.index(c.panel), 0]
        (line,) = a.plot(c.x, c.y, c.style, label=c.label)
        art[c.panel].append(line)
        a.set_xlabel(c.x_label)
        a.set_ylabel(c.y_label)
    for a in axes[:, 0]:
        a.grid(True, alpha=0.3)
        if a.lines:
            a.legend(fontsize=8)
    verdict = ("not completed: " + result.reason if not result.completed else
               {None: "", True: ": passed", False: ": failed"}[result.passed])
    axes[0, 0].set_title(f"{result.standard}, {result.vehicle.name or 'vehicle'}{verdict}",
                         fontsize=9)
    return PlotResult(fig, axes, art)
