"""A drive log against the identified and the prior model (:mod:`lazyveh_ctrl.identify`)."""

from __future__ import annotations

from .base import PlotResult, axes_grid

__all__ = ["plot_fit"]

_UNITS = {"r": "rad/s", "a_y": "m/s$^2$", "v_y": "m/s", "beta": "rad"}


def plot_fit(ident, log, ax=None) -> PlotResult:
    """Each logged signal against the fitted and the prior model, and its residual.

    Parameters
    ----------
    ident : Identification
        From :func:`~lazyveh_ctrl.identify.fit_transient` or
        :func:`~lazyveh_ctrl.identify.fit_steady_state` (with a vehicle).
    log : DriveLog
        The log it was fitted to.
    ax : array of matplotlib.axes.Axes, optional
        Two panels per logged signal (the signal, its residual log - fit),
        in one column; default a new figure.

    Returns
    -------
    PlotResult
        ``artists['log']``, ``artists['fit']``, ``artists['prior']`` and
        ``artists['residual']``: a line per signal.
    """
    from ..identify import model_outputs

    fit = model_outputs(log, ident.vehicle, **ident.model_inputs())
    prior = model_outputs(log, ident.prior, **ident.model_inputs())
    names = list(fit)
    fig, axes = axes_grid(ax, (2 * len(names), 1), figsize=(8.0, 2.2 * 2 * len(names)),
                          sharex=True, layout="constrained")
    art = {"log": [], "fit": [], "prior": [], "residual": []}
    for k, name in enumerate(names):
        top, bottom = axes[2 * k, 0], axes[2 * k + 1, 0]
        (a,) = top.plot(log.time, log.measured[name], ".", ms=2, color="0.6", label="log")
        (b,) = top.plot(log.time, fit[name], color="C0", label=f"fitted ({ident.method})")
        (c,) = top.plot(log.time, prior[name], "--", color="C3", lw=1, label="prior")
        (d,) = bottom.plot(log.time, log.measured[name] - fit[name], color="C0", lw=0.8)
        bottom.axhline(0.0, color="k", lw=0.6)
        top.set_ylabel(f"{name} [{_UNITS[name]}]")
        bottom.set_ylabel(f"log - fit [{_UNITS[name]}]")
        for a_ in (top, bottom):
            a_.grid(True, alpha=0.3)
        art["log"].append(a)
        art["fit"].append(b)
        art["prior"].append(c)
        art["residual"].append(d)
    axes[0, 0].legend(fontsize=8, loc="upper right")
    axes[0, 0].set_title(f"{ident.vehicle.name}: {ident.verdict}", fontsize=9)
    axes[-1, 0].set_xlabel("time [s]")
    return PlotResult(fig, axes, art)
