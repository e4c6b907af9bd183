"""The report's figures: each names the studies it draws and a plotting function.

:data:`FIGURES` lists every figure in report order: the chapter's Figs.
1.5-1.27 (file names in :data:`CHAPTER_FIGURES`), then figures beyond the
chapter. A figure's ``plot`` is called with the values of its ``needs``, in
order, and returns a matplotlib figure; it computes nothing that goes into
``numbers.json``. If a study it needs failed, the figure is skipped with the
reason. A caption names the speeds of the run: it is a template whose
``{s.<role>}`` fields are filled from the run's
:class:`~lazyveh_ctrl.report.studies.Speeds`, or a function of ``quick`` and
the speeds.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from functools import partial

import numpy as np

from .studies import (
    CHAPTER_TOP_SPEED,
    MC_DT,
    MC_SEED,
    Speeds,
    chapter_speeds,
    monte_carlo_samples,
    speed_top,
)

__all__ = ["CHAPTER_FIGURES", "FIGURES", "PARTS", "Figure", "part_of", "placeholder"]

#: File name of each chapter figure, by figure number.
CHAPTER_FIGURES = {
    "1.5": "fig_1_05_inputs_maneuver_1.png",
    "1.6": "fig_1_06_vy_maneuver_1.png",
    "1.7": "fig_1_07_r_maneuver_1.png",
    "1.8": "fig_1_08_ay_maneuver_1.png",
    "1.9": "fig_1_09_inputs_maneuver_2.png",
    "1.10": "fig_1_10_vy_maneuver_2.png",
    "1.11": "fig_1_11_r_maneuver_2.png",
    "1.12": "fig_1_12_ay_maneuver_2.png",
    "1.13": "fig_1_13_surface_vy.png",
    "1.14": "fig_1_14_surface_r.png",
    "1.15": "fig_1_15_surface_ay.png",
    "1.16": "fig_1_16_merge_surface.png",
    "1.17": "fig_1_17_icr_map.png",
    "1.18": "fig_1_18_tangent_point.png",
    "1.19": "fig_1_19_icr_speed_magnitude.png",
    "1.20": "fig_1_20_icr_speed_rate.png",
    "1.21": "fig_1_21_icr_steer_magnitude.png",
    "1.22": "fig_1_22_icr_steer_rate.png",
    "1.23": "fig_1_23_clothoid.png",
    "1.24": "fig_1_24_road_1.png",
    "1.25": "fig_1_25_road_2.png",
    "1.26": "fig_1_26_sideslip_detail.png",
    "1.27": "fig_1_27_speed_effect_sideslip.png",
}


#: The parts of the report, in page order: ``(anchor, title)``. Each figure
#: belongs to one (:func:`part_of`), as the chapter orders its sections.
PARTS = (
    ("steady-state", "Steady state (Sects. 1.1-1.2)"),
    ("maneuvers", "Maneuvers (Sect. 1.3.1, Figs. 1.5-1.12)"),
    ("maps", "Steady-state surface maps (Sect. 1.3.1, Figs. 1.13-1.16)"),
    ("icr", "ICR map (Sect. 1.3.2, Figs. 1.17-1.22)"),
    ("roads", "Roads and path following (Sects. 1.3.3-1.3.4, Figs. 1.23-1.27)"),
    ("beyond", "Beyond the chapter"),
)
# The first chapter figure of each chapter part.
_PART_STARTS = ((5, "maneuvers"), (13, "maps"), (17, "icr"), (23, "roads"))
# Beyond-chapter figures that draw the chapter's own equations.
_STEADY_STATE_FILES = ("extra_steady_state_responses.png",)


def part_of(figure) -> str:
    """The anchor of the part of :data:`PARTS` a figure belongs to.

    Parameters
    ----------
    figure : Figure or FigureRecord
        Anything with ``file`` and ``chapter``.

    Returns
    -------
    str
        A chapter figure goes to its section of the chapter; a figure
        beyond it to ``'beyond'``, except the steady-state responses
        (eqs. 1.62-1.66), which go to ``'steady-state'``.
    """
    if figure.chapter is None:
        return "steady-state" if figure.file in _STEADY_STATE_FILES else "beyond"
    number = int(figure.chapter.split(".")[1])
    part = "steady-state"
    for start, name in _PART_STARTS:
        if number >= start:
            part = name
    return part


@dataclasses.dataclass(frozen=True)
class Figure:
    """A figure of the report.

    Attributes
    ----------
    file : str
        File name in the output folder.
    caption : str or callable
        What it shows: a template with ``{s.<role>}`` fields of the run's
        :class:`~lazyveh_ctrl.report.studies.Speeds` (``'Road 1 at
        {s.road1:.3g} m/s'``), or ``caption(quick, speeds) -> str``.
    chapter : str or None
        Chapter figure number (``'1.5'`` ...), None beyond the chapter.
    needs : tuple of str
        The studies it draws (or ``'vehicle'``, ``'quick'``).
    plot : callable
        ``plot(*values) -> matplotlib.figure.Figure``.
    """

    file: str
    caption: str | Callable
    chapter: str | None
    needs: tuple[str, ...]
    plot: Callable

    def caption_text(self, quick: bool, speeds: Speeds | None = None) -> str:
        """The caption for a run with this ``quick`` and these speeds.

        Parameters
        ----------
        quick : bool
        speeds : Speeds, optional
            Default the chapter's (:func:`~lazyveh_ctrl.report.studies.chapter_speeds`).

        Returns
        -------
        str
        """
        speeds = chapter_speeds() if speeds is None else speeds
        if callable(self.caption):
            return self.caption(quick, speeds)
        return self.caption.format(s=speeds)


def placeholder(message: str):
    """A small figure saying why the real one is not available."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 2))
    ax.axis("off")
    ax.text(0.5, 0.5, "not available for this vehicle:\n" + message, ha="center",
            va="center", wrap=True, fontsize=9)
    return fig


# -- the plotting functions -------------------------------------------------------------
def _inputs(maneuver):
    from ..plotting import plot_maneuver_inputs

    return plot_maneuver_inputs(maneuver).figure


def _qss(comparison, output):
    from ..plotting import plot_qss_comparison

    return plot_qss_comparison(comparison, output).figure


_PAIR_COLOURS = {"fig_1_16_speed": ("tab:blue", "navy"), "fig_1_16_steer": ("tab:red", "darkred")}


def _surface(surface_map, scenario_pairs, pair_responses, output):
    import matplotlib.pyplot as plt

    from ..plotting import plot_surface_map

    traj = [{"v_x": r.inputs[0], "delta": r.inputs[1], "value": r.outputs[output],
             "label": m.description or m.name, "color": col}
            for name, colours in _PAIR_COLOURS.items()
            for m, r, col in zip(scenario_pairs[name], pair_responses[name], colours,
                                 strict=True)]
    fig = plt.figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(projection="3d")
    plot_surface_map(surface_map, output, ax=ax, trajectories=traj)
    ax.legend(loc="upper left", fontsize="small")
    return fig


def _merge(surface_map, merge_response):
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    from ..plotting import plot_surface_map

    r = merge_response
    fig = plt.figure(figsize=(13, 4.2))
    for i, sig in enumerate(("v_y", "r", "a_y")):
        ax = fig.add_subplot(1, 3, i + 1, projection="3d")
        plot_surface_map(surface_map, sig, ax=ax, trajectories=[
            {"v_x": r.inputs[0], "delta": r.inputs[1], "value": r.outputs[sig],
             "label": "merge", "color": "tab:red"}])
        ax.yaxis.set_major_locator(MaxNLocator(4))  # the steer axis is short in three panels
    return fig


def _icr(icr_map):
    from ..plotting import plot_icr_map

    res = plot_icr_map(icr_map)
    _legend_below(res.ax)
    return res.figure


def _tangent(vehicle, handling):
    from ..plotting import plot_tangent_point

    return plot_tangent_point(vehicle, np.linspace(0.2, speed_top(handling, CHAPTER_TOP_SPEED),
                                                   200)).figure


def _pair(icr_map, scenario_pairs, pair_responses, name):
    from ..plotting import plot_icr_map

    paths = []
    for m, r, col in zip(scenario_pairs[name], pair_responses[name], ("tab:blue", "tab:red"),
                         strict=True):
        x0, y0 = np.asarray(r.outputs["x_0"]), np.asarray(r.outputs["y_0"])
        ok = np.isfinite(x0) & np.isfinite(y0)
        paths.append({"x_0": x0[ok], "y_0": y0[ok], "label": m.description, "color": col})
    res = plot_icr_map(icr_map, paths=paths)
    _legend_below(res.ax)  # the legend's corner holds the speed labels
    return res.figure


def _legend_below(ax, ncol: int = 2) -> None:
    """Move the legend of ``ax`` below the figure's panels, off the data and the labels."""
    handles, labels = ax.get_legend_handles_labels()
    if ax.get_legend() is not None:
        ax.get_legend().remove()
    ax.figure.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize=8)


def _clothoid():
    from ..plotting import plot_clothoid

    return plot_clothoid(200.0, (-5.0, 5.0)).figure


def _road(result):
    from ..plotting import plot_road_following

    return plot_road_following(result).figure


def _sideslip(result):
    import matplotlib.pyplot as plt

    from ..plotting import plot_sideslip_detail

    fig, ax = plt.subplots(figsize=(6, 6))
    plot_sideslip_detail(result, ax=ax)
    return fig


def _speed_effect(runs, handling):
    import matplotlib.pyplot as plt

    from ..plotting import plot_speed_effect

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    plot_speed_effect(list(runs), ax=axes, tangent_speed=handling.tangent_speed)
    return fig


def _steady_state_responses(vehicle):
    from ..plotting import plot_steady_state_responses

    return plot_steady_state_responses(vehicle).figure


def _pole_locus(vehicle, quick):
    from ..plant import handling
    from ..plotting import plot_pole_locus

    h = handling(vehicle)
    top = 1.3 * h.critical_speed if math.isfinite(h.critical_speed) else 40.0
    # quick: the default range of plot_pole_locus on a coarser grid
    return plot_pole_locus(vehicle, np.linspace(5.0, top, 80) if quick else None).figure


_BODE_SPEEDS = (10.0, 15.0, 20.0, 25.0, 30.0)


def _bode_speeds(top: float) -> list[float]:
    """The speeds of the Bode family up to ``top`` [m/s].

    Those of ``_BODE_SPEEDS`` (10 to 30 m/s) up to ``top``; for an oversteer
    car whose top speed is below 10 m/s (a critical speed below about
    10.5 m/s), the same five speeds scaled to end at ``top``.
    """
    return ([v for v in _BODE_SPEEDS if v <= top]
            or [top * v / _BODE_SPEEDS[-1] for v in _BODE_SPEEDS])


def _bode(vehicle, handling):
    from ..plotting import plot_bode_family

    top = speed_top(handling, CHAPTER_TOP_SPEED)
    return plot_bode_family(vehicle, _bode_speeds(top), "r").figure


def _bode_caption(quick: bool, speeds: Speeds) -> str:
    shown = _bode_speeds(speeds.top)
    return (f"Bode family delta -> r at {shown[0]:.3g}-{shown[-1]:.3g} m/s (python-control "
            "bode_plot on the LPV family).")


def _laziness(lmap):
    from ..plotting import plot_laziness_map

    return plot_laziness_map(lmap).figure


def _laws(feedforward_laws):
    import matplotlib.pyplot as plt

    from ..plotting import plot_cross_track_error

    fig, axes = plt.subplots(2, 1, figsize=(8, 7))
    for ax, (road, runs) in zip(axes, feedforward_laws.items(), strict=True):
        plot_cross_track_error(list(runs.values()), ax=ax)
        ax.set_title(f"{road} at {runs['static'].v_x:g} m/s")
    fig.tight_layout()
    return fig


def _mismatch(feedback_mismatch):
    import matplotlib.pyplot as plt

    from ..follow import LANE_HALF_WIDTH
    from ..plotting import plot_cross_track_error

    runs = feedback_mismatch["runs"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 7))
    plot_cross_track_error(runs[0::2], ax=axes[0], lane_half_width=LANE_HALF_WIDTH)
    axes[0].set_title(f"feed-forward alone (dotted: the lane, +-{LANE_HALF_WIDTH:g} m)")
    plot_cross_track_error(runs[1::2], ax=axes[1], lane_half_width=LANE_HALF_WIDTH)
    axes[1].set_title("feed-forward + LQR")
    fig.tight_layout()
    return fig


def _monte_carlo(quick, monte_carlo, road2, speeds):
    import matplotlib.pyplot as plt

    from ..follow import LANE_HALF_WIDTH, off_road

    n = monte_carlo_samples(quick)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4), layout="constrained")
    for ax, (k, e) in zip(axes, monte_carlo.items(), strict=True):
        e = np.asarray(e, dtype=float)
        on = e[~off_road(e)]  # the cars that stay on the road (nan: diverged)
        left = e.size - on.size
        title = f"{k}: {on.size} of {e.size} on the road"
        if on.size:
            ax.hist(on, bins=max(5, n // 10),
                    color="tab:blue" if "lqr" not in k else "tab:green")
            title += f", mean {np.mean(on):.3g} m, max {np.max(on):.3g} m"
            ax.set_xlabel("max cross-track error [m]")
            ax.set_ylabel("plants [-]")
            if left:
                ax.text(0.98, 0.95, f"{left} left the road (> {LANE_HALF_WIDTH:g} m)",
                        transform=ax.transAxes, ha="right", va="top", color="tab:red")
        else:  # no distribution to draw: say so instead of an empty 0-1 axis
            ax.axis("off")
            ax.text(0.5, 0.5, f"all {e.size} plants left the road\n(max cross-track error "
                    f"> {LANE_HALF_WIDTH:g} m, or the run diverged)", transform=ax.transAxes,
                    ha="center", va="center", color="tab:red")
        ax.set_title(title, fontsize="medium")
    fig.suptitle(f"Monte Carlo on {road2.name or 'road 2'} at {speeds.monte_carlo:.3g} m/s: "
                 f"{n} plants around the car (seed {MC_SEED}), static law alone and with LQR",
                 fontsize="medium")
    return fig


def _speed_profile(speed_profile_runs):
    from ..plotting import plot_speed_profile

    runs = speed_profile_runs
    return plot_speed_profile(runs["profile"], runs["static"].road,
                              a_y_max=runs["limits"]["a_y_max"],
                              results=[runs["constant"], runs["static"],
                                       runs["inverse"]]).figure


def _laziness_limit(laziness_limit):
    from ..plotting import plot_laziness_limit

    return plot_laziness_limit(laziness_limit).figure


def _loop_margins(steering_loop):
    from ..plotting.margins import plot_margins

    return plot_margins(steering_loop["margins"]).figure


def _monte_carlo_caption(quick: bool, speeds: Speeds) -> str:
    return (f"Monte Carlo ({monte_carlo_samples(quick)} plants, seed {MC_SEED}, "
            "lazyveh_ctrl.robustness.sweep): max cross-track error on road 2 at "
            f"{speeds.monte_carlo:.3g} m/s with "
            "m, I_z uniform +-10 % and C_a1, C_a2 uniform +-15 %, static law alone and with "
            f"LQR, sampled every {MC_DT:g} s.")


# -- the list ---------------------------------------------------------------------------
def _chapter(number: str, caption: str, needs: tuple[str, ...], plot: Callable) -> Figure:
    return Figure(CHAPTER_FIGURES[number], caption, number, needs, plot)


_V0, _V1 = "{s.maneuver_1[0]:.3g}", "{s.maneuver_1[1]:.3g}"
_MANEUVERS = (("maneuver 1", f"v_x {_V0} -> {_V1} -> {_V0} m/s at constant delta (eq. 1.71)"),
              ("maneuver 2", "delta 0 -> delta_1 at 1 deg/s at {s.maneuver_2:.3g} m/s "
                             "(eq. 1.74)"))
_SURFACE = (f"with the transient responses of Fig. 1.16's scenarios: {_V0} -> {_V1} m/s at "
            "delta of eq. (1.71) in 2 s and 4 s (blue), 0 -> delta_1 at {s.maneuver_2:.3g} m/s "
            "in 1 s and 2 s (red).")
_PAIRS = {
    "1.19": ("fig_1_19", "effect of the magnitude of Delta v_x at constant delta = 2 deg "
             f"({_V0} -> {_V1} m/s and {_V0} -> {{s.top:.3g}} m/s, both at 7.5 m/s^2)"),
    "1.20": ("fig_1_20", "effect of the rate Delta v_x/Delta t at delta = 2 deg "
             f"({_V0} -> {_V1} m/s in 2 s and in 1 s)"),
    "1.21": ("fig_1_21", "effect of the magnitude of Delta delta at v_x = {s.maneuver_2:.3g} "
             "m/s (1 -> 2 deg in 1 s, 1 -> 3 deg in 2 s)"),
    "1.22": ("fig_1_22", "effect of the rate Delta delta/Delta t at v_x = {s.maneuver_2:.3g} "
             "m/s (1 -> 2 deg in 1 s and in 0.5 s)"),
}


def _speed_effect_caption(quick: bool, speeds: Speeds) -> str:
    v = [f"{x:.3g}" for x in speeds.road1_effect]
    return (f"Road 1 at {', '.join(v[:-1])} and {v[-1]} m/s: side slip and distance of the "
            "global ICR from the road centre of curvature.")
_LAZINESS = ("Laziness map of {kind} ramps: max |a_y - a_y,QSS| and the time it exceeds 1 % of "
             "a_y,max, over ramp magnitude x rate (the claims of Figs. 1.19-1.22 as numbers).")

#: Every figure of the report, in order.
FIGURES: tuple[Figure, ...] = (
    # Figs. 1.5-1.12: the two chapter maneuvers
    *(fig for n, (label, what) in enumerate(_MANEUVERS, start=1) for fig in (
        _chapter(f"1.{1 + 4 * n}", f"Steer and speed inputs of {label}: {what}.",
                 (f"maneuver_{n}",), _inputs),
        *(_chapter(f"1.{2 + 4 * n + k}", f"QSS against transient {sig} in {label}, with the "
                   "error (transient - QSS).", (f"maneuver_{n}_qss",), partial(_qss, output=sig))
          for k, sig in enumerate(("v_y", "r", "a_y"))))),
    # Figs. 1.13-1.16: steady-state surfaces
    *(_chapter(num, f"Steady-state surface map of {sig} over (v_x, delta), {_SURFACE}",
               ("surface_map", "scenario_pairs", "pair_responses"),
               partial(_surface, output=sig))
      for sig, num in (("v_y", "1.13"), ("r", "1.14"), ("a_y", "1.15"))),
    _chapter("1.16", f"The merge of Fig. 1.16 (delta 3 -> 0 deg while v_x {_V0} -> "
             "{s.top:.3g} m/s in 3 s): its transient v_y, r and a_y over the steady-state "
             "surfaces.",
             ("surface_map", "merge_response"), _merge),
    # Figs. 1.17-1.22: the ICR map and the scenario pairs on it
    _chapter("1.17", "ICR map: steady-state ICR (x_0, y_0) in the body frame, eqs. "
             "(1.78)-(1.79); black lines constant v_x, green lines constant delta.",
             ("icr_map",), _icr),
    _chapter("1.18", "Tangent point x_0 against speed: on the rear axle at low speed, at the "
             "mass centre at the tangent speed.", ("vehicle", "handling"), _tangent),
    *(_chapter(num, f"Transient ICR paths over the ICR map: {text}.",
               ("icr_map", "scenario_pairs", "pair_responses"), partial(_pair, name=name))
      for num, (name, text) in _PAIRS.items()),
    # Figs. 1.23-1.27: roads
    _chapter("1.23", "Euler spiral (clothoid) of eqs. (1.80)-(1.81), a = 200 m, -5 < t < 5.",
             (), _clothoid),
    _chapter("1.24", "Road 1 at {s.road1:.3g} m/s with the static law delta = kappa/S_kappa: "
             "road, path, road centres of curvature and global ICR; below, the cross-track "
             "error over arc length.", ("road1_run",), _road),
    _chapter("1.25", "Road 2 at {s.road2:.3g} m/s with the static law: road, path, road centres "
             "of curvature and global ICR; below, the cross-track error over arc length.",
             ("road2_run",), _road),
    _chapter("1.26", "Side slip on road 1 at {s.road1:.3g} m/s, exaggerated 10x: road tangent, "
             "body heading and velocity, radii to the road centre and the ICR.", ("road1_run",),
             _sideslip),
    _chapter("1.27", _speed_effect_caption, ("road1_speed_runs", "handling"), _speed_effect),
    # beyond the chapter
    Figure("extra_steady_state_responses.png", "Steady-state responses S_y, S_r, S_beta, S_a, "
           "S_kappa against speed (eqs. 1.62-1.66 for the chapter car).", None, ("vehicle",),
           _steady_state_responses),
    Figure("extra_pole_locus.png", "Pole locus of the lateral plant (1.14) over speed.", None,
           ("vehicle", "quick"), _pole_locus),
    Figure("extra_bode_family.png", _bode_caption, None, ("vehicle", "handling"), _bode),
    *(Figure(f"extra_laziness_map_{kind}.png", _LAZINESS.format(kind=kind), None,
             (f"laziness_map_{kind}",), _laziness) for kind in ("steer", "speed")),
    Figure("extra_feedforward_laws.png", "Feed-forward laws compared on the nominal plant: "
           "cross-track error of the static (chapter), preview and inverse laws on road 1 at "
           "{s.road1:.3g} m/s and road 2 at {s.road2:.3g} m/s.", None, ("feedforward_laws",),
           _laws),
    Figure("extra_feedback_mismatch.png", "Feedback under mismatch on road 2 at "
           "{s.mismatch:.3g} m/s: the "
           "plant has C_a1 20 % high and C_a2 20 % low; static and inverse feed-forward alone "
           "and with the scheduled LQR on the path errors.", None, ("feedback_mismatch",),
           _mismatch),
    Figure("extra_monte_carlo.png", _monte_carlo_caption, None,
           ("quick", "monte_carlo", "road2", "speeds"), _monte_carlo),
    Figure("extra_speed_profile.png", "Road 1 along the limit speed profile (a_y 4 m/s^2, "
           "a_x in [-3, 2] m/s^2): v_x(s) under the lateral limit, the a_y it asks for, and "
           "the cross-track error of the static law at the profile's mean speed (constant) "
           "and of the static and inverse laws along the profile.", None,
           ("speed_profile_runs",), _speed_profile),
    Figure("extra_laziness_map_steer_fiala.png", "Laziness map of steer ramps on a Fiala "
           "tire (mu 0.9): the ramps of the steer map run on the saturating plant, the QSS "
           "is still the linear S-gains; compare with the linear tire's map above.", None,
           ("laziness_map_fiala",), _laziness),
    Figure("extra_laziness_limit.png", "Where the car stops being lazy: the QSS error of "
           "the yaw rate, side slip and a_y against the a_y level of maneuver 2's ramp on a "
           "Fiala tire (mu 0.9), predicted by the linear S-gains and by the nonlinear "
           "steady state; the 5 % and 10 % crossings.", None, ("laziness_limit",),
           _laziness_limit),
    Figure("extra_steering_loop_margins.png", "The steering loop is lazy too: phase margin and "
           "delay margin T_max (the largest extra steering delay with the loop stable) of the "
           "inverse + LQR loop against v_x, on the ideal actuator and on one with T_d = 0.2 s "
           "and tau_s = 0.1 s, the LQR designed with it, and with integral action (the LQR "
           "that ignores it is unstable there: a negative delay margin).", None,
           ("steering_loop",), _loop_margins),
)
