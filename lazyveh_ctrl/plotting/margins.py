"""The steering loop's margins against the speed (:mod:`lazyveh_ctrl.margins`)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .base import PlotResult, axes_grid

__all__ = ["plot_margins"]


def plot_margins(margins, ax=None) -> PlotResult:
    r"""Phase margin and delay margin :math:`T_{max}` of the steering loop against :math:`v_x`.

    Parameters
    ----------
    margins : LoopMargins or mapping of str to LoopMargins
        From :func:`lazyveh_ctrl.margins.loop_margins`; a mapping draws each
        under its label (e.g. the design that ignores the actuator and the
        one that knows it).
    ax : array of 2 matplotlib.axes.Axes, optional
        The two panels (phase margin, delay margin); default a new figure.

    Returns
    -------
    PlotResult
        ``artists['phase']`` and ``artists['delay']`` (a line per label),
        ``artists['zero']`` (the delay margin's 0: below it the loop is
        unstable with the actuator's own delay).
    """
    cases = dict(margins) if isinstance(margins, Mapping) else {"": margins}
    fig, axes = axes_grid(ax, (2, 1), figsize=(7.0, 5.6), sharex=True, layout="constrained")
    art = {"phase": [], "delay": [], "zero": []}
    for i, (label, m) in enumerate(cases.items()):
        words = f"{label} (T_d = {m.T_d:g} s)" if label else f"T_d = {m.T_d:g} s"
        (p,) = axes[0, 0].plot(m.v_x, m.phase_margin, "o-", color=f"C{i}", label=words)
        (d,) = axes[1, 0].plot(m.v_x, 1e3 * np.asarray(m.delay_margin), "o-", color=f"C{i}",
                               label=words)
        art["phase"].append(p)
        art["delay"].append(d)
    art["zero"].append(axes[1, 0].axhline(0.0, color="k", lw=0.8))
    axes[0, 0].set_ylabel("phase margin [deg]")
    axes[1, 0].set_ylabel(r"delay margin $T_{max}$ [ms]")
    axes[1, 0].set_xlabel(r"$v_x$ [m/s]")
    axes[0, 0].set_title("steering loop broken at the commanded steer")
    for a in axes[:, 0]:
        a.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    return PlotResult(fig, axes, art)
