"""Figures of roads and road following (Figs. 1.23-1.27).

Each function takes ``ax=None`` (a new figure is made when it is None) and
returns a :class:`~lazyveh_ctrl.plotting.base.PlotResult` (a
``ct.ControlPlot``); none calls ``show()``. Angles are radians in the
arguments and degrees on the axes. Every ICR is drawn where
:func:`~lazyveh_ctrl.plotting.base.drawable_icr` says.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..core.geometry import fresnel_point
from ..follow import LANE_HALF_WIDTH, FollowResult, departure
from .base import PlotResult, axes_grid, drawable_icr, new_axes

__all__ = [
    "plot_clothoid",
    "plot_cross_track_error",
    "plot_road_following",
    "plot_sideslip_detail",
    "plot_speed_profile",
    "plot_speed_effect",
]


def plot_clothoid(a: float = 200.0, t_range: tuple[float, float] = (-5.0, 5.0), ax=None,
                  n: int = 4001) -> PlotResult:
    r"""The Euler spiral of eqs. (1.80)-(1.81), Fig. 1.23.

    Parameters
    ----------
    a : float
        Scale [m] (the chapter: 200).
    t_range : (float, float)
        Parameter range (the chapter: -5 < t < 5).
    ax : matplotlib.axes.Axes, optional
    n : int
        Number of points.

    Returns
    -------
    PlotResult
        Artists ``'clothoid'`` and ``'ends'`` (the asymptotic points
        :math:`\pm a/2 (1, 1)`).
    """
    fig, ax = new_axes(ax)
    t = np.linspace(*t_range, n)
    x, y, _, _ = fresnel_point(a, t)
    line = ax.plot(x, y, lw=1.2, label=f"clothoid a = {a:g} m")
    ends = ax.plot([-a / 2, a / 2], [-a / 2, a / 2], "k+", ms=10, label="limit points")
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_title("Euler spiral (Fig. 1.23)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left")
    return PlotResult(fig, ax, {"clothoid": line, "ends": ends})


def _road_kappa_scale(road) -> float:
    """The road's tightest curvature [1/m] (the scale of :func:`drawable_icr`)."""
    kappa = road.sample(1.0).kappa
    return float(np.max(np.abs(kappa))) if kappa.size else 0.0


def _trace(a, i: int | None):
    a = np.asarray(a)
    return a if i is None or a.ndim == 1 else a[i]


def _speed_words(result) -> str:
    """``'at v_x = 22 m/s'`` or ``'along the speed profile NAME'``."""
    if getattr(result, "profile", None) is None:
        return f"at v_x = {result.v_x:.4g} m/s"
    return f"along the speed profile {result.profile.name or '(unnamed)'}"


def _plant_words(result, i: int | None) -> str:
    """The law, the feedback and the plant of a run, for a title."""
    law = f"{result.law} law" + (f" + {result.feedback}" if result.feedback else
                                 ", no feedback")
    plant = result.plant if i is None or not result.batch else result.plant[i]
    model = result.vehicle.name or "(unnamed)"
    name = plant.name or "(unnamed)"
    if plant is result.vehicle or plant == result.vehicle:
        return f"{law}; plant = controller model {model}"
    return f"{law}; plant {name} ({plant.tire.model} tire), controller model {model}"


def plot_road_following(result: FollowResult, ax=None, *, trace: int | None = None,
                        icr: bool = True, centers: bool = True,
                        lane_half_width: float = LANE_HALF_WIDTH,
                        margin: float = 0.08) -> PlotResult:
    """Road, centres of curvature, path, global ICR and path error (Figs. 1.24-1.25).

    A path error of a few metres cannot be seen at the scale of a road of
    hundreds, so a second panel gives the cross-track error over arc
    length, between the lane bounds. The map is framed on the road: the
    centres of curvature and the ICR, which run off to infinity where the
    road straightens, are cut at the frame instead of stretching it. The
    titles name the road, the speed, the law, the feedback, the plant and
    whether the car left the road (its cross-track error passed
    ``lane_half_width``, or the run diverged).

    Parameters
    ----------
    result : FollowResult
        From :func:`lazyveh_ctrl.follow_road`.
    ax : matplotlib.axes.Axes or array of two Axes, optional
        Axes of the map alone, or of the map and the error panel (a
        column). Without it a new figure holds the map and, below it, the
        error panel.
    trace : int, optional
        Which plant of a batch result (default the first).
    icr, centers : bool
        Draw the global ICR path (eqs. 1.48-1.49) and the road's centres of
        curvature (eq. 1.99).
    lane_half_width : float
        Half-width of the lane [m]: the bounds drawn on the error panel
        and the verdict in the title (default
        :data:`~lazyveh_ctrl.follow.LANE_HALF_WIDTH`).
    margin : float
        Margin around the road's extent, as a fraction of its larger side
        (at least 5 m).

    Returns
    -------
    PlotResult
        ``axes`` is ``[[map]]``, or ``[[map], [error]]`` with an error
        panel. Artists ``'road'``, ``'path'``, ``'icr'``, ``'centers'``,
        ``'errors'`` (the error line, if drawn), ``'lane'`` (the lane
        bounds) and ``'left_road'`` (the cross where the car left it).
    """
    smp = result.road.sample(1.0)
    pad = max(margin * max(np.ptp(smp.x), np.ptp(smp.y)), 5.0)
    if ax is None:  # the map's height from the road's aspect, the error panel below
        width, height = np.ptp(smp.x) + 2 * pad, np.ptp(smp.y) + 2 * pad
        map_h = float(np.clip(6.5 * height / width, 2.5, 7.0))
        fig, axes = axes_grid(None, (2, 1), figsize=(7.0, map_h + 3.6),
                              layout="constrained", height_ratios=(map_h + 0.6, 1.8))
    else:
        grid = np.atleast_1d(np.asarray(ax, dtype=object))
        fig, axes = axes_grid(grid, (min(grid.size, 2), 1))
    ax = axes[0, 0]
    error_ax = axes[1, 0] if axes.shape[0] == 2 else None
    i = 0 if trace is None and np.ndim(result.cross_track_error) == 2 else trace
    art = {"road": ax.plot(smp.x, smp.y, "k-", lw=2.5, alpha=0.35, label="road")}
    out = result.response.outputs
    x, y = _trace(out["X"], i), _trace(out["Y"], i)
    art["path"] = ax.plot(x, y, "C0-", lw=1.0, label=f"path ({result.law})")
    if centers:
        xc, yc = result.road_centers
        art["centers"] = ax.plot(xc, yc, "C2--", lw=1.0, label="road centre of curvature")
    if icr:
        xi, yi = drawable_icr(_trace(result.icr_path[0], i), _trace(result.icr_path[1], i),
                              _trace(out["kappa"], i), _road_kappa_scale(result.road))
        art["icr"] = ax.plot(xi, yi, "C3:", lw=1.2, label="global ICR")
    ax.set_aspect("equal")
    ax.set_xlim(smp.x.min() - pad, smp.x.max() + pad)
    ax.set_ylim(smp.y.min() - pad, smp.y.max() + pad)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    e, s = _trace(result.cross_track_error, i), _trace(result.s, i)
    j = departure(e, lane_half_width)
    verdict = (f"on the road (|error| <= {lane_half_width:g} m)" if j is None else
               f"LEFT THE ROAD at s = {s[j]:.0f} m (|error| > {lane_half_width:g} m)")
    title = (f"{result.road.name or 'road'} {_speed_words(result)}\n"
             f"{_plant_words(result, i)}")
    ax.set_title(title if error_ax is not None else f"{title}\n{verdict}", fontsize="medium")
    ax.grid(True, alpha=0.3)
    # below the map, off the road and the traces
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize="small")
    art["errors"], art["lane"], art["left_road"] = [], [], []
    if error_ax is None:
        return PlotResult(fig, axes, art)
    art["errors"] = error_ax.plot(s, e, "C0-", lw=1.0, label="cross-track error")
    error_ax.axhline(0.0, color="0.6", lw=0.8)
    art["lane"] = [error_ax.axhline(sign * lane_half_width, color="C3", ls=":", lw=1)
                   for sign in (-1, 1)]
    if j is not None and np.isfinite(e[j]):
        art["left_road"] = error_ax.plot(s[j], e[j], "x", color="C3", ms=9, mew=2)
    finite = np.abs(e[np.isfinite(e)])
    peak = f"{float(finite.max()):.3g} m" if finite.size else "nan"
    error_ax.set_xlabel("arc length s [m]")
    error_ax.set_ylabel("cross-track\nerror [m]")
    error_ax.set_title(f"cross-track error (left +, dotted: the lane), max |error| {peak}:\n"
                       f"{verdict}", fontsize="medium")
    error_ax.grid(True, alpha=0.3)
    return PlotResult(fig, axes, art)


def plot_sideslip_detail(result: FollowResult, s: float | None = None, ax=None, *,
                         exaggerate: float = 10.0, length: float = 15.0,
                         trace: int | None = None) -> PlotResult:
    """Heading of the car against the road tangent at one point, exaggerated (Fig. 1.26).

    Parameters
    ----------
    result : FollowResult
    s : float, optional
        Arc length [m] of the point (default where the road curvature is
        largest, at the middle of that stretch).
    ax : matplotlib.axes.Axes, optional
    exaggerate : float
        Factor applied to the heading error and the side slip when drawn.
    length : float
        Length of the drawn arrows [m].
    trace : int, optional
        Plant of a batch result.

    Returns
    -------
    PlotResult
        Artists ``'road'``, ``'path'``, ``'tangent'``, ``'heading'``,
        ``'velocity'``, ``'radii'``.
    """
    fig, ax = new_axes(ax)
    i = 0 if trace is None and np.ndim(result.cross_track_error) == 2 else trace
    s_ref = np.asarray(_trace(result.s_ref, 0 if i is None else i))
    k = np.asarray(result.road.curvature(s_ref))
    if s is None:
        big = np.flatnonzero(np.abs(k) >= 0.999 * np.max(np.abs(k)))
        j = int(big[big.size // 2])
    else:
        j = int(np.argmin(np.abs(s_ref - s)))
    out = result.response.outputs
    xc, yc = float(_trace(out["X"], i)[j]), float(_trace(out["Y"], i)[j])
    psi = float(_trace(out["psi"], i)[j])
    beta = float(_trace(out["beta"], i)[j])
    theta = float(result.road.heading(_trace(result.s, i)[j]))
    lo, hi = max(0.0, s_ref[j] - 3 * length), s_ref[j] + 3 * length
    ss = np.linspace(lo, hi, 200)
    rx, ry = result.road.position(ss)
    art = {"road": ax.plot(rx, ry, "k-", lw=2.5, alpha=0.35, label="road")}
    near = (s_ref >= lo) & (s_ref <= hi)
    art["path"] = ax.plot(_trace(out["X"], i)[near], _trace(out["Y"], i)[near], "C0-",
                          lw=1.0, label="path")
    psi_d = theta + exaggerate * (psi - theta)
    vel_d = theta + exaggerate * (psi + beta - theta)

    def arrow(angle, color, label):
        return [ax.annotate("", xy=(xc + length * np.cos(angle), yc + length * np.sin(angle)),
                            xytext=(xc, yc), arrowprops={"arrowstyle": "->", "color": color}),
                ax.plot([], [], color=color, label=label)[0]]

    art["tangent"] = arrow(theta, "k", "road tangent")
    art["heading"] = arrow(psi_d, "C1", f"body heading (x{exaggerate:g})")
    art["velocity"] = arrow(vel_d, "C0", f"velocity (x{exaggerate:g})")
    xo, yo = result.road_centers
    xi, yi = drawable_icr(_trace(result.icr_path[0], i), _trace(result.icr_path[1], i),
                          _trace(result.response.outputs["kappa"], i),
                          _road_kappa_scale(result.road))
    art["radii"] = []
    if np.isfinite(xo[j]):
        art["radii"] += ax.plot([xc, xo[j]], [yc, yo[j]], "C2--", lw=0.8,
                                label="to road centre")
    if np.isfinite(xi[j]):
        art["radii"] += ax.plot([xc, xi[j]], [yc, yi[j]], "C3:", lw=0.8, label="to ICR")
    ax.set_xlim(xc - 2 * length, xc + 2 * length)
    ax.set_ylim(yc - 2 * length, yc + 2 * length)
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_title(f"side slip {np.degrees(beta):.2f} deg at s = {s_ref[j]:.0f} m (Fig. 1.26)")
    ax.legend(loc="best", fontsize="small")
    return PlotResult(fig, ax, art)


def plot_speed_effect(results: Sequence[FollowResult], ax=None, *,
                      tangent_speed: float | None = None) -> PlotResult:
    """Side slip and ICR deviation from the road centre at several speeds (Fig. 1.27).

    Parameters
    ----------
    results : sequence of FollowResult
        Runs of one road at different speeds (the chapter: road 1 at 10, 15,
        20 m/s).
    ax : array of two matplotlib.axes.Axes, optional
        Axes of the side slip and the ICR deviation (a column).
    tangent_speed : float, optional
        The car's tangent speed [m/s]: the run at it (to 1e-6 relative) is
        labelled ``= v_t``.

    Returns
    -------
    PlotResult
        ``axes`` has shape ``(2, 1)``; artists ``'beta'`` and
        ``'icr_deviation'`` (one line per run).
    """
    fig, grid = axes_grid(ax, (2, 1), sharex=True)
    axes = grid[:, 0]
    art = {"beta": [], "icr_deviation": []}
    for res in results:
        out = res.response.outputs
        s = np.asarray(res.s_ref)
        beta = np.asarray(out["beta"])
        xo, yo = res.road_centers
        x_0, y_0 = drawable_icr(out["X_0"], out["Y_0"], out["kappa"],
                                _road_kappa_scale(res.road))
        dev = np.hypot(x_0 - xo, y_0 - yo)
        lbl = _speed_words(res).removeprefix("at ")
        if tangent_speed is not None and res.v_x is not None \
                and np.isclose(res.v_x, tangent_speed, rtol=1e-6):
            lbl += " = v_t"
        art["beta"] += axes[0].plot(s, np.degrees(beta), label=lbl)
        art["icr_deviation"] += axes[1].plot(s, dev, label=lbl)
    axes[0].set_ylabel(r"$\beta$ [deg]")
    axes[1].set_ylabel("|ICR - road centre| [m]")
    axes[1].set_xlabel("s = v_x t [m]")
    axes[0].set_title("Effect of v_x on side slip and ICR deviation (Fig. 1.27)")
    for a in axes:
        a.grid(True, alpha=0.3)
    axes[0].legend(fontsize="small")  # the same runs in both panels
    return PlotResult(fig, grid, art)


def plot_cross_track_error(results: Sequence[FollowResult], ax=None, *,
                           labels: Sequence[str] | None = None,
                           lane_half_width: float | None = None) -> PlotResult:
    """Cross-track error over arc length for several runs (laws, plants).

    Parameters
    ----------
    results : sequence of FollowResult
    ax : matplotlib.axes.Axes, optional
    labels : sequence of str, optional
        Default ``law`` (``+ lqr``) and the max error.
    lane_half_width : float, optional
        [m] A run whose error passes it (or diverges) has left the road
        (:func:`~lazyveh_ctrl.follow.off_road`): its line stops there, with
        a cross and "left the road at s = ..." (past that point the nearest
        road point, and so the error, mean nothing).

    Returns
    -------
    PlotResult
        Artists ``'errors'`` (one line per run, first trace of a batch) and
        ``'left_road'`` (the crosses).
    """
    fig, ax = new_axes(ax)
    art = {"errors": [], "left_road": []}
    for k, res in enumerate(results):
        e = np.asarray(res.cross_track_error)
        s = np.asarray(res.s)
        if e.ndim == 2:
            e, s = e[0], s[0]
        name = labels[k] if labels is not None else (
            res.law + (f" + {res.feedback}" if res.feedback else "")
            + f" (max {float(np.nanmax(np.abs(e))):.3g} m)")
        j = departure(e, lane_half_width) if lane_half_width is not None else None
        if j is not None:
            name += f", left the road at s = {s[j]:.0f} m"
            line = ax.plot(s[:j + 1], e[:j + 1], label=name)
            art["left_road"] += ax.plot(s[j], e[j], "x", color=line[0].get_color(), ms=9,
                                        mew=2)
            art["errors"] += line
        else:
            art["errors"] += ax.plot(s, e, label=name)
    if lane_half_width is not None:
        for sign in (-1, 1):
            ax.axhline(sign * lane_half_width, color="0.6", ls=":", lw=1)
    ax.set_xlabel("arc length s [m]")
    ax.set_ylabel("cross-track error [m] (left +)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return PlotResult(fig, ax, art)


def plot_speed_profile(profile, road, *, a_y_max: float | None = None,
                       results: Sequence[FollowResult] = (), ax=None) -> PlotResult:
    r"""A speed profile over the road, its lateral-acceleration limit, and path errors.

    Parameters
    ----------
    profile : lazyveh_ctrl.speed_profile.SpeedProfile
        The profile :math:`v_x(s)`.
    road : Road
        The road it drives.
    a_y_max : float, optional
        Lateral-acceleration limit [m/s^2]: draws the speed it allows,
        :math:`\sqrt{a_{y,max}/|\kappa(s)|}`, and the profile's
        :math:`|a_y| = v_x^2|\kappa|` against it.
    results : sequence of FollowResult, optional
        Runs along the profile (or at constant speed): their cross-track
        errors over arc length go in the lowest panel.
    ax : array of matplotlib.axes.Axes, optional
        Two axes (speed, a_y), or three with ``results`` (speed, a_y, error),
        in a column.

    Returns
    -------
    PlotResult
        ``axes`` has shape ``(2, 1)`` or ``(3, 1)``; artists ``'v_x'``,
        ``'v_limit'``, ``'a_y'``, ``'a_y_max'``, ``'errors'``.
    """
    rows = 3 if results else 2
    fig, grid = axes_grid(ax, (rows, 1), sharex=True, figsize=(7, 2.4 * rows),
                          layout="constrained")
    axes = grid[:, 0]
    s = np.linspace(0.0, min(road.length, profile.length), 2001)
    v = profile(s)
    kappa = np.abs(road.evaluate(s).kappa)
    art = {"v_x": axes[0].plot(s, v, "C0-", label=f"profile: {profile.name or 'v_x(s)'}"),
           "v_limit": [], "a_y": [], "a_y_max": [], "errors": []}
    art["a_y"] = axes[1].plot(s, v**2 * kappa, "C0-", label=r"$v_x^2|\kappa|$")
    if a_y_max is not None:
        with np.errstate(divide="ignore"):
            v_lim = np.sqrt(a_y_max / kappa)
        top = 1.15 * float(np.max(v))
        art["v_limit"] = axes[0].plot(s, np.where(v_lim <= top, v_lim, np.nan), "C3--",
                                      lw=1, label=r"$\sqrt{a_{y,max}/|\kappa|}$")
        art["a_y_max"] = [axes[1].axhline(a_y_max, color="C3", ls="--", lw=1,
                                          label=f"a_y_max = {a_y_max:g} m/s$^2$")]
    axes[0].set_ylabel(r"$v_x$ [m/s]")
    axes[1].set_ylabel(r"$|a_y|$ [m/s$^2$]")
    axes[1].set_ylim(0.0, 1.15 * max(float(np.max(v**2 * kappa)), a_y_max or 0.0, 1e-9))
    for res in results:
        e, s_run = np.asarray(res.cross_track_error), np.asarray(res.s)
        if e.ndim == 2:
            e, s_run = e[0], s_run[0]
        label = res.law + (f" + {res.feedback}" if res.feedback else "")
        label += " " + _speed_words(res)
        art["errors"] += axes[2].plot(s_run, e, label=f"{label} (max "
                                                      f"{float(np.max(np.abs(e))):.3g} m)")
    if results:
        axes[2].set_ylabel("cross-track error [m]")
    axes[-1].set_xlabel("arc length s [m]")
    axes[0].set_title(f"{road.name or 'road'}: speed profile and its limits",
                      fontsize="medium")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="best")
    return PlotResult(fig, grid, art)
