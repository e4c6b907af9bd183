"""Handling figures: pole locus, Bode family, steady-state responses, the laziness limit."""

from __future__ import annotations

import math

import control as ct
import matplotlib.ticker as mticker
import numpy as np

from ..core.conventions import OUTPUTS
from ..errors import OperatingPointError, OptionError
from ..plant import CRITICAL_FRACTION, Handling, LateralPlantFamily, handling, steady_state_gains
from ..vehicle import Vehicle
from .base import PlotResult, axes_grid, new_axes, spread_labels

__all__ = ["plot_bode_family", "plot_handling_diagram", "plot_laziness_limit",
           "plot_pole_locus", "plot_steady_state_responses"]

#: Unit of each output per radian of steer: of the S-gains and of a Bode magnitude.
_GAIN_UNITS = {"v_y": "m/s/rad", "r": "1/s", "beta": "-", "a_y": "m/s$^2$/rad",
               "kappa": "1/(m rad)"}
_S_LABELS = {name: f"${symbol}$ [{_GAIN_UNITS[name]}]" for name, symbol in (
    ("v_y", "S_y"), ("r", "S_r"), ("beta", r"S_\beta"), ("a_y", "S_a"), ("kappa", r"S_\kappa"))}


def plot_pole_locus(family: LateralPlantFamily | Vehicle, v_x=None, ax=None) -> PlotResult:
    """Pole locus of the lateral plant over speed, coloured by v_x.

    The colour scale spans the plotted speeds; labels at round speeds and an
    arrow show which way the poles move as :math:`v_x` grows, and a cross
    marks the pole at the origin at the critical speed of an oversteer car.
    Where the poles bunch up (an oversteer car's real poles near the
    origin) a label that would cover another moves above or below its
    pole, with a leader line, or is left out if there is no room.

    Parameters
    ----------
    family : LateralPlantFamily or Vehicle
        The LPV family to draw (its speed grid); a Vehicle is drawn on
        ``v_x``.
    v_x : array_like, optional
        Speed grid [m/s] for a Vehicle; default 5-40 m/s (5 m/s to 1.3 v_c
        for an oversteer car).
    ax : matplotlib.axes.Axes, optional
        Axes to draw in.

    Returns
    -------
    PlotResult
        ``artists['locus']`` (scatter), ``artists['labels']`` (the speed
        labels), ``artists['direction']`` (the arrow) and
        ``artists['critical']`` (the marker of the critical speed, if any).
    """
    if isinstance(family, LateralPlantFamily):
        fam, vehicle = family, family.vehicle
        h = handling(vehicle)
    else:
        vehicle = family
        h = handling(vehicle)
        if v_x is None:
            top = 1.3 * h.critical_speed if math.isfinite(h.critical_speed) else 40.0
            v_x = np.linspace(5.0, top, 300)
        fam = LateralPlantFamily(vehicle, v_x)
    poles = fam.poles()
    fig, ax = new_axes(ax)
    speeds = np.repeat(fam.v_x, poles.shape[1])
    sc = ax.scatter(poles.real.ravel(), poles.imag.ravel(), c=speeds, s=6, cmap="viridis",
                    vmin=fam.v_x.min(), vmax=fam.v_x.max())
    fig.colorbar(sc, ax=ax, label=r"$v_x$ [m/s]")
    artists = {"locus": sc, "labels": []}
    # The pole that moves most (the upper one of a pair, else the rightmost).
    lead = poles[np.arange(len(poles)), np.argmax(poles.imag + 1e-9 * poles.real, axis=1)]
    span = np.ptp(fam.v_x)
    step = 10.0 if span > 20 else 5.0 if span > 8 else 1.0
    for mark in np.arange(np.ceil(fam.v_x.min() / step) * step, fam.v_x.max() + 1e-9, step):
        k = int(np.argmin(np.abs(fam.v_x - mark)))
        artists["labels"].append(ax.annotate(
            f"{mark:g} m/s", (lead[k].real, lead[k].imag), xytext=(4, 4),
            textcoords="offset points", fontsize="x-small", color="0.25"))
    k0 = len(lead) // 4
    k1 = min(len(lead) - 1, k0 + max(1, len(lead) // 20))
    artists["direction"] = ax.annotate(
        "", xy=(lead[k1].real, lead[k1].imag), xytext=(lead[k0].real, lead[k0].imag),
        arrowprops={"arrowstyle": "->", "color": "C3", "lw": 1.5})
    legend = None
    if math.isfinite(h.critical_speed):
        (artists["critical"],) = ax.plot(
            [0.0], [0.0], "rx", ms=10, mew=2,
            label=f"pole at 0: $v_c$ = {h.critical_speed:.2f} m/s")
        legend = ax.legend(loc="best")
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(r"Re $s$ [1/s]")
    ax.set_ylabel(r"Im $s$ [rad/s]")
    ax.set_title(f"Pole locus over speed: {vehicle.name or 'vehicle'} "
                 f"(arrow: increasing $v_x$)", fontsize="medium")
    spread_labels(fig, artists["labels"], avoid=[legend, artists.get("critical")])
    return PlotResult(fig, ax, artists)


def plot_bode_family(family: LateralPlantFamily | Vehicle, v_x=(10.0, 15.0, 20.0, 25.0, 30.0),
                     output: str = "r", omega=None, ax=None) -> PlotResult:
    """Bode plots of delta -> ``output`` at several speeds (python-control).

    Parameters
    ----------
    family : LateralPlantFamily or Vehicle
        The LPV family (its speeds); a Vehicle is drawn at ``v_x``.
    v_x : sequence of float
        Speeds [m/s] for a Vehicle.
    output : str
        ``'r'`` or ``'a_y'`` (any plant output works).
    omega : array_like, optional
        Frequencies [rad/s]; default 0.1-100 rad/s.
    ax : array of matplotlib.axes.Axes, shape (2, 1), optional
        Magnitude and phase axes (python-control's ``ax`` of ``bode_plot``).

    Returns
    -------
    PlotResult
        python-control's lines, axes and figure; the legend (one entry
        per speed) sits right of the magnitude panel, off the curves.
        ``artists['control']`` is python-control's ``ControlPlot``.

    Raises
    ------
    OperatingPointError
        If there is no speed to draw (python-control's ``bode_plot`` needs one).
    """
    omega = np.geomspace(0.1, 100.0, 400) if omega is None else omega
    fam = family if isinstance(family, LateralPlantFamily) else LateralPlantFamily(family, v_x)
    if np.size(fam.v_x) == 0:
        raise OperatingPointError("v_x must hold at least one speed [m/s] for the Bode "
                                  "family, got none")
    vehicle = fam.vehicle
    responses = fam.frequency_response(omega, output=output)
    for resp, v in zip(responses, fam.v_x, strict=True):
        resp.sysname = f"v_x = {v:g} m/s"
    title = f"Bode family delta -> {output}: {vehicle.name or 'vehicle'}"
    cplt = ct.bode_plot(responses, dB=False, deg=True, ax=ax, show_legend=False, title=title)
    top = cplt.axes[0, 0]
    top.set_ylabel(f"|{output} / delta| [{_GAIN_UNITS[output]}]")
    # python-control's legend sits inside the magnitude panel, on the curves.
    lines = [line for line in top.get_lines() if not line.get_label().startswith("_")]
    legend = np.full(cplt.axes.shape, None, dtype=object)
    legend[0, 0] = top.legend(lines, [line.get_label() for line in lines], loc="upper left",
                              bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                              fontsize="small")
    res = PlotResult(cplt.figure, cplt.axes, {"control": cplt}, lines=cplt.lines,
                     legend=legend)
    if ax is None:  # python-control's layout again, with room for the legend
        res.set_plot_title(title)
    return res


def plot_steady_state_responses(vehicle: Handling | Vehicle, v_x=None, outputs=OUTPUTS,
                                ax=None) -> PlotResult:
    """Steady-state responses S_* against speed (eqs. 1.62-1.66 for the chapter car).

    The characteristic speed (understeer) or critical speed (oversteer) and
    the tangent speed are marked.

    Parameters
    ----------
    vehicle : Handling or Vehicle
        The car's handling (:func:`lazyveh_ctrl.handling`, whose speeds are
        marked), or the car.
    v_x : array_like, optional
        Speeds [m/s]; default 1-40 m/s, or 1 m/s to
        :data:`~lazyveh_ctrl.plant.CRITICAL_FRACTION` of a critical speed.
    outputs : sequence of str
        Which responses to draw.
    ax : array of matplotlib.axes.Axes, optional
        One axes per output (a column); default a new figure with one row
        each.

    Returns
    -------
    PlotResult
        ``axes`` has shape ``(len(outputs), 1)``; ``artists[name]`` is the
        line of each response.
    """
    h = vehicle if isinstance(vehicle, Handling) else handling(vehicle)
    vehicle = h.vehicle
    if v_x is None:
        v_c = h.critical_speed
        top = CRITICAL_FRACTION * v_c if math.isfinite(v_c) else 40.0
        v_x = np.linspace(1.0, top, 300)
    v_x = np.asarray(v_x, dtype=float)
    gains = steady_state_gains(vehicle, v_x)
    fig, axes = axes_grid(ax, (len(outputs), 1), sharex=True,
                          figsize=(6, 1.8 * len(outputs)))
    artists = {}
    for panel, name in zip(axes[:, 0], outputs, strict=True):
        (artists[name],) = panel.plot(v_x, gains[..., OUTPUTS.index(name)], "b-")
        panel.set_ylabel(_S_LABELS[name])
        panel.grid(True, alpha=0.3)
        marks = [(h.characteristic_speed, "characteristic", "g"),
                 (h.critical_speed, "critical", "r"), (h.tangent_speed, "tangent", "m")]
        for speed, label, colour in marks:
            if speed is not None and v_x.min() <= speed <= v_x.max():  # never inf
                panel.axvline(speed, color=colour, ls="--", lw=1,
                              label=f"{label} {speed:.2f} m/s")
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel(r"$v_x$ [m/s]")
    fig.suptitle(f"Steady-state responses: {vehicle.name or 'vehicle'}")
    return PlotResult(fig, axes, artists)


#: Share of the limit a_y over which the understeer gradient sets its axis: it runs
#: off to infinity at the limit, where the saturating axle's force stops growing.
_GRADIENT_RANGE = 0.9


def _gradient_limits(a_y, gradient, limit, k_l):
    """y-limits of the gradient panel: the curve below the limit's spike, and ``k_l``.

    Returns ``(low, high, clipped)``; ``clipped`` says whether the curve
    leaves the axis near the limit.
    """
    shown = np.isfinite(gradient)
    if np.isfinite(limit):
        shown &= np.abs(a_y) <= _GRADIENT_RANGE * limit
    values = np.append(gradient[shown], k_l)
    low, high = float(np.min(values)), float(np.max(values))
    pad = 0.15 * max(high - low, 0.05 * max(abs(low), abs(high)), 1e-6)
    low, high = low - pad, high + pad
    finite = gradient[np.isfinite(gradient)]
    clipped = bool(finite.size and (finite.max() > high or finite.min() < low))
    return low, high, clipped


def plot_handling_diagram(diagram, ax=None) -> PlotResult:
    r"""The handling diagram: :math:`\delta - l\kappa` and the understeer gradient over a_y.

    The gradient :math:`d(\delta - l\kappa)/da_y` runs off to infinity as
    the first axle saturates; its axis spans the curve up to 90 % of the
    limit a_y (and the linear tire's :math:`K l`, eq. 1.31), and the legend
    says how far the curve leaves it. Unstable steady states are crossed
    out on both panels, and the legend counts them.

    Parameters
    ----------
    diagram : lazyveh_ctrl.nonlinear.HandlingDiagram
        From :func:`lazyveh_ctrl.handling_diagram`.
    ax : array of two matplotlib.axes.Axes, optional
        Axes of the two panels (a column).

    Returns
    -------
    PlotResult
        ``axes`` has shape ``(2, 1)``; ``artists['steer']``,
        ``artists['gradient']`` (lines), ``artists['linear']`` (the line at
        :math:`K l`), ``artists['limit']`` (the limit a_y, where there
        is one) and ``artists['unstable']`` (crosses on both panels at the
        unstable steady states, ``diagram.stable`` False: an eigenvalue of
        the linearisation in Re >= 0; none if every one is stable).
    """
    fig, axes = axes_grid(ax, (2, 1), sharex=True, figsize=(6.5, 5.5), layout="constrained")
    steer_ax, grad_ax = axes[:, 0]
    car = diagram.vehicle
    a_y = np.asarray(diagram.a_y, dtype=float)
    gradient = np.degrees(np.asarray(diagram.understeer_gradient, dtype=float))
    k_l = math.degrees(car.stability_factor * car.wheelbase)
    limit = diagram.a_y_limit
    low, high, clipped = _gradient_limits(a_y, gradient, limit, k_l)
    label = "understeer gradient"
    if clipped:
        far = gradient[np.nanargmax(np.abs(gradient))]
        label += f" (off the axis near the limit, to {far:.3g})"
    unit = "deg/(m/s$^2$)"
    art = {"steer": steer_ax.plot(a_y, np.degrees(diagram.delta_minus_l_kappa), "C0-",
                                  label=r"$\delta - l\kappa$"),
           "gradient": grad_ax.plot(a_y, gradient, "C1-", label=label),
           "linear": [grad_ax.axhline(k_l, color="0.5", ls=":", lw=1,
                                      label=f"linear tire: K l = {k_l:.3g} {unit}")],
           "limit": [], "unstable": []}
    grad_ax.set_ylim(low, high)
    unstable = ~np.asarray(diagram.stable, dtype=bool)
    if unstable.any():
        # the unstable steady states (an eigenvalue of the linearisation in Re >= 0)
        words = f"unstable steady state ({int(unstable.sum())} of {unstable.size})"
        for panel, y, label in ((steer_ax, np.degrees(diagram.delta_minus_l_kappa), words),
                                (grad_ax, gradient, None)):
            art["unstable"].extend(panel.plot(a_y[unstable], y[unstable], "x", color="C3",
                                              ms=4, mew=1, label=label))
    if np.isfinite(limit):
        for panel in (steer_ax, grad_ax):
            art["limit"].append(panel.axvline(limit, color="C3", ls="--", lw=1,
                                              label=f"limit {limit:.3g} m/s$^2$ "
                                                    f"({diagram.limit_behaviour})"))
    steer_ax.set_ylabel(r"$\delta - l\kappa$ [deg]")
    grad_ax.set_ylabel(f"gradient [{unit}]")
    grad_ax.set_xlabel(r"$a_y$ [m/s$^2$]")
    steer_ax.set_title(f"Handling diagram: {car.name or 'vehicle'} ({car.tire.model} tire)",
                       fontsize="medium")
    for panel in (steer_ax, grad_ax):
        panel.grid(True, alpha=0.3)
        panel.legend(fontsize="small", loc="upper left")
    return PlotResult(fig, axes, art)


_LIMIT_SIGNAL_LABELS = {"v_y": "$v_y$", "r": "$r$", "beta": r"$\beta$", "a_y": "$a_y$",
                        "kappa": r"$\kappa$"}
_PREDICTION_LABELS = {"linear": "linear S-gains", "nonlinear": "nonlinear steady state"}
_PREDICTION_STYLES = {"linear": "-", "nonlinear": "--"}
_THRESHOLD_MARKERS = (("o", "circles"), ("s", "squares"), ("^", "triangles"),
                      ("D", "diamonds"))


def _crossing_text(crossing) -> str:
    """'0.42', 'never' or '<= 0.10' for a legend entry."""
    if crossing.status == "crossed":
        return f"{crossing.level:.2f}"
    return "never" if crossing.status == "never" else f"$\\leq$ {crossing.level:.2f}"


def plot_laziness_limit(result, ax=None, *, outputs=None) -> PlotResult:
    r"""The laziness limit: each QSS prediction's max error against the a_y level.

    One line per prediction (solid: the linear S-gains, dashed: the
    nonlinear steady state) and signal (a colour each), the thresholds as
    horizontal lines, and the crossings marked on the lines (one marker
    shape per threshold, filled for the linear prediction, open for the
    nonlinear one). The crossing levels are written in the legend, which
    sits outside the axes so that no text covers the curves. The bottom
    axis is the level (a fraction of the limit), the top axis the same in
    m/s^2.

    Parameters
    ----------
    result : lazyveh_ctrl.laziness.LazinessLimit
        From :func:`lazyveh_ctrl.laziness.laziness_limit`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw in; default a new figure.
    outputs : sequence of str, optional
        Which of ``result.outputs`` to draw (default all); ``'worst'`` draws
        the largest error of the outputs.

    Returns
    -------
    PlotResult
        ``artists['lines']`` (a dict by ``(prediction, output)``),
        ``artists['thresholds']`` (the horizontal lines),
        ``artists['crossings']`` (one marker per crossing inside the sweep)
        and ``artists['top_axis']`` (the a_y axis).
    """
    names = list(result.outputs if outputs is None else
                 ([outputs] if isinstance(outputs, str) else outputs))
    for name in names:
        if name not in result.outputs + ("worst",):
            raise OptionError(f"outputs must be among {', '.join(result.outputs)} or "
                              f"'worst'; got {name!r}")
    if len(result.thresholds) > len(_THRESHOLD_MARKERS):
        raise OptionError(f"plot_laziness_limit marks at most {len(_THRESHOLD_MARKERS)} "
                          f"thresholds, got {len(result.thresholds)}")
    fig, ax = new_axes(ax, figsize=(9.0, 4.8), layout="constrained")
    levels = result.levels
    art = {"lines": {}, "thresholds": [], "crossings": []}
    colours = {name: f"C{i}" for i, name in enumerate(names)}
    for pred in ("linear", "nonlinear"):
        for name in names:
            cross = [result.crossing(pred, th, name) for th in result.thresholds]
            summary = ", ".join(f"{th:.0%}: {_crossing_text(c)}"
                                for th, c in zip(result.thresholds, cross, strict=True))
            label = (f"{_LIMIT_SIGNAL_LABELS.get(name, name)}, {_PREDICTION_LABELS[pred]} "
                     f"({summary})")
            (line,) = ax.plot(levels, 100 * result.errors[pred][name],
                              _PREDICTION_STYLES[pred], color=colours[name], lw=1.5,
                              label=label)
            art["lines"][(pred, name)] = line
            for (marker, _), c in zip(_THRESHOLD_MARKERS, cross, strict=False):
                if c.status != "crossed":
                    continue
                (dot,) = ax.plot([c.level], [100 * c.threshold], marker, ms=7, mew=1.5,
                                 color=colours[name],
                                 mfc=colours[name] if pred == "linear" else "white",
                                 zorder=4)
                art["crossings"].append(dot)
    styles = (":", "-.", (0, (5, 1)), (0, (1, 3)))
    for (_, word), th, ls in zip(_THRESHOLD_MARKERS, result.thresholds, styles,
                                      strict=False):
        art["thresholds"].append(ax.axhline(
            100 * th, color="0.3", ls=ls, lw=1,
            label=f"{th:.0%} of the peak (crossings: {word})"))
    ax.set_yscale("log")
    # Plain numbers at 1, 2, 5 x 10^k %: the thresholds read directly off the axis.
    ax.yaxis.set_major_locator(mticker.LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(mticker.FuncFormatter(lambda y, _: f"{y:g}"))
    ax.yaxis.set_minor_formatter(mticker.NullFormatter())
    ax.set_xlim(0.0, 1.0)
    ax.set_xlabel(r"$a_y$ level [fraction of the $a_y$ limit]")
    ax.set_ylabel(r"max $|y - y_{QSS}|$ / max $|y|$ [%]")
    a_lim = result.a_y_limit
    top = ax.secondary_xaxis("top", functions=(lambda f: f * a_lim, lambda a: a / a_lim))
    basis = "limit" if result.limit_basis == "steady state" else r"$\mu g$"
    top.set_xlabel(f"$a_y$ [m/s$^2$] ({basis} {a_lim:.3g} m/s$^2$)")
    art["top_axis"] = top
    ax.grid(True, which="both", alpha=0.25)
    car = result.vehicle
    ax.set_title(f"Laziness limit: {car.name or 'vehicle'}, {car.tire.model} tire, "
                 f"{result.kind} maneuver", fontsize="medium")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small",
              borderaxespad=0.0)
    return PlotResult(fig, ax, art)
