"""The plotting layer: ControlPlot results, ax= everywhere, plots of data objects, layout."""

import dataclasses
import inspect

import control as ct
import matplotlib.pyplot as plt
import numpy as np
import pytest
from _layout import _layout_problems, _overlapping_texts, _text_boxes  # tests/ on sys.path
from matplotlib.lines import Line2D

from lazyveh_ctrl import (
    LateralPlantFamily,
    Vehicle,
    compare_qss,
    handling,
    maneuvers,
    plotting,
    roads,
    steady_state_gains,
)
from lazyveh_ctrl.errors import LazyVehError, OptionError
from lazyveh_ctrl.laziness import LazinessMap
from lazyveh_ctrl.maps import icr_map, tangent_point_curve
from lazyveh_ctrl.nonlinear import handling_diagram
from lazyveh_ctrl.plotting import (
    plot_bode_family,
    plot_handling_diagram,
    plot_icr_map,
    plot_laziness_map,
    plot_maneuver_inputs,
    plot_pole_locus,
    plot_qss_comparison,
    plot_road_following,
    plot_steady_state_responses,
)
from lazyveh_ctrl.plotting.base import PlotResult, drawable_icr
from lazyveh_ctrl.vehicle import Tire

CAR = Vehicle.from_preset("chapter")
OVERSTEER = Vehicle.from_preset("oversteer-demo")
FIALA = dataclasses.replace(CAR, tire=Tire("fiala", mu=0.9))


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _renderer(fig):
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def _layout(fig, renderer=None) -> list:
    """The layout problems of ``_layout`` and every text that runs off the figure.

    ``renderer``: that of the figure's last draw, if nothing changed since (else drawn).
    """
    renderer = renderer or _renderer(fig)
    box = fig.bbox.padded(1.0)
    return _layout_problems(fig, renderer) + [
        f"{name} runs off the figure" for name, corners in _text_boxes(fig, renderer)
        if not all(box.contains(x, y) for x, y in corners)]


def _small_lazy_map(rate_lazier=True, magnitude_shorter=True) -> LazinessMap:
    """A 2 x 3 laziness map whose claims are as asked (no simulation)."""
    err = np.array([[0.1, 0.2, 0.4], [0.1, 0.3, 0.5]])
    dev = np.array([[1.0, 0.8, 0.5], [2.0, 1.5, 1.0]])
    if not rate_lazier:
        err[0, 2] = 0.15
    if not magnitude_shorter:
        dev[1, 0] = 0.5
    return LazinessMap("steer", np.radians([1.0, 2.0]), np.radians([0.5, 1.0, 2.0]), "a_y",
                       err, dev, 0.05)


@pytest.fixture(scope="module")
def steer_ramp_comparison():
    return compare_qss(CAR, maneuvers.chapter_steer_ramp(CAR))


@pytest.fixture(scope="module")
def mismatch_run():
    """Road 2 (short exit) at 15 m/s on a plant with a 20 % stiffer front axle, no feedback."""
    from lazyveh_ctrl import follow_road

    plant = dataclasses.replace(CAR, cornering_stiffness_front=1.2 * CAR.cornering_stiffness_front,
                                name="stiff front")
    return follow_road(CAR, roads.chapter_road_2(exit_length=20.0), 15.0, plant=plant,
                       check=False)


# -- the result is python-control's ControlPlot -------------------------------------------

def test_every_plot_function_takes_ax_and_no_axes():
    for name in plotting.__all__:
        params = inspect.signature(getattr(plotting, name)).parameters
        assert "ax" in params and "axes" not in params and "error_ax" not in params, name


def _control_plots():
    """A cheap plot of each layout: one panel, a column, a row, python-control's own."""
    d = handling_diagram(FIALA, 20.0, n=21)
    return {
        "one panel": lambda: plotting.plot_clothoid(n=51),
        "column": lambda: plot_maneuver_inputs(maneuvers.chapter_steer_ramp(CAR),
                                               np.linspace(0.0, 5.0, 11)),
        "handling diagram": lambda: plot_handling_diagram(d),
        "row": lambda: plot_laziness_map(_small_lazy_map()),
        "bode": lambda: plot_bode_family(CAR, v_x=(10.0, 20.0), omega=np.geomspace(1, 10, 5)),
    }


@pytest.mark.parametrize("kind", list(_control_plots()))
def test_result_is_a_control_plot(kind):
    cplt = _control_plots()[kind]()
    assert isinstance(cplt, ct.ControlPlot) and isinstance(cplt, PlotResult)
    assert cplt.axes.ndim == 2 and cplt.figure is cplt.axes[0, 0].figure
    # python-control's lines: an array of the axes' shape, a list of Line2D in each,
    # every one drawn in its own panel
    assert cplt.lines.shape == cplt.axes.shape and cplt.legend.shape == cplt.axes.shape
    for idx, lines in np.ndenumerate(cplt.lines):
        assert isinstance(lines, list)
        assert all(isinstance(line, Line2D) and line.axes is cplt.axes[idx] for line in lines)
    assert sum(map(len, cplt.lines.flat)) > 0 or kind == "row"  # the row draws images
    for idx, legend in np.ndenumerate(cplt.legend):
        assert legend is cplt.axes[idx].get_legend()
    cplt.set_plot_title("my title")
    assert cplt.figure.get_suptitle() == "my title"


def test_lines_are_the_data_of_each_panel():
    m = maneuvers.chapter_steer_ramp(CAR)
    t = np.linspace(0.0, 5.0, 11)
    cplt = plot_maneuver_inputs(m, t)
    v, d = m.inputs(t)
    np.testing.assert_allclose(cplt.lines[0, 0][0].get_ydata(), np.degrees(d))
    np.testing.assert_allclose(cplt.lines[1, 0][0].get_ydata(), v)


def test_ax_takes_one_axes_or_an_array_of_the_panels():
    fig, axes = plt.subplots(1, 2)
    cplt = plot_laziness_map(_small_lazy_map(), ax=axes)
    assert cplt.figure is fig and cplt.axes[0, 1] is axes[1]
    fig, axes = plt.subplots(2, 1)
    cplt = plot_maneuver_inputs(maneuvers.chapter_steer_ramp(CAR), [0.0, 1.0, 2.0], ax=list(axes))
    assert cplt.axes[1, 0] is axes[1]
    with pytest.raises(OptionError, match=r"ax must be 2 Axes \(panels 2 x 1\), got 3"):
        plot_maneuver_inputs(maneuvers.chapter_steer_ramp(CAR), ax=plt.subplots(3, 1)[1])
    with pytest.raises(LazyVehError, match="ax must be one Axes"):
        plotting.plot_clothoid(n=11, ax=plt.subplots(1, 2)[1])


def test_pole_locus_of_a_family_draws_its_poles():
    fam = LateralPlantFamily(CAR, [5.0, 10.0, 20.0])
    res = plot_pole_locus(fam)
    assert res.ax is res.axes[0, 0]
    drawn = res.artists["locus"].get_offsets()
    poles = fam.poles().ravel()
    np.testing.assert_allclose(drawn[:, 0], poles.real)
    np.testing.assert_allclose(drawn[:, 1], poles.imag)
    # ... and they are python-control's poles of each plant.
    ref = np.concatenate([np.sort_complex(sys.poles()) for sys in fam])
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(ref), rtol=1e-12)


def test_steady_state_responses_into_given_axes():
    fig, axes = plt.subplots(2, 1)
    v = np.linspace(2.0, 30.0, 15)
    res = plot_steady_state_responses(handling(CAR), v_x=v, outputs=("r", "kappa"), ax=axes)
    assert res.figure is fig and res.axes[0, 0] is axes[0]
    np.testing.assert_allclose(res.artists["kappa"].get_ydata(),
                               steady_state_gains(CAR, v, output="kappa"))
    # The tangent speed (15 m/s, S_beta = 0) is marked.
    labels = [line.get_label() for line in axes[0].get_lines()]
    assert "tangent 15.00 m/s" in labels


def test_bode_family_into_given_axes_matches_evalfr():
    fig, axes = plt.subplots(2, 1, squeeze=False)
    fam = LateralPlantFamily(CAR, [10.0, 25.0])
    omega = np.geomspace(0.5, 50.0, 40)
    res = plot_bode_family(fam, output="a_y", omega=omega, ax=axes)
    assert res.figure is fig
    mag = res.lines[0, 0][1].get_ydata()  # the 25 m/s trace, python-control's lines
    assert mag is axes[0, 0].get_lines()[1].get_ydata()
    ref = np.abs([ct.evalfr(fam[1]["a_y", "delta"], 1j * w) for w in omega])
    np.testing.assert_allclose(mag, ref, rtol=1e-10)


def test_drawable_icr_hides_straights_and_gentle_turns():
    x, y = drawable_icr([1.0, np.inf, 3.0, 4.0], [1.0, 2.0, 3.0, 4.0],
                        [0.01, 0.0, 0.0005, -0.002], 0.01)
    np.testing.assert_array_equal(np.isnan(x), [False, True, True, False])
    assert x[3] == 4.0 and np.isnan(y[1])


@pytest.mark.parametrize("bad", ["a_yy", "delta"])
def test_bode_family_names_a_plant_output(bad):
    with pytest.raises(OptionError, match="output must be one of 'v_y', 'r', 'beta'"):
        plot_bode_family(CAR, output=bad)


def test_speed_profile_plot_draws_the_profile_and_its_limit():
    from lazyveh_ctrl import speed_profile
    from lazyveh_ctrl.plotting import plot_speed_profile

    road = roads.chapter_road_2()
    prof = speed_profile.limit(CAR, road, a_y_max=4.0, a_x_min=-3.0, a_x_max=2.0, v_x_max=30.0)
    res = plot_speed_profile(prof, road, a_y_max=4.0)
    s, v = res.artists["v_x"][0].get_data()
    np.testing.assert_allclose(v, prof(s))
    _, a_y = res.artists["a_y"][0].get_data()
    assert a_y.max() <= 4.0 * 1.01 and a_y.max() > 3.9  # the profile rides the limit
    assert res.axes.shape == (2, 1) and res.axes[0, 0].get_ylabel() == "$v_x$ [m/s]"


def test_cross_track_error_stops_where_the_car_left_the_road():
    from types import SimpleNamespace

    from lazyveh_ctrl.plotting import plot_cross_track_error

    s = np.linspace(0.0, 100.0, 101)
    e = np.where(s < 40.0, 0.01 * s, 0.4 * (s - 40.0) + 0.4)  # leaves +-2 m at s = 44
    run = SimpleNamespace(cross_track_error=e, s=s, law="static", feedback=None)
    res = plot_cross_track_error([run], lane_half_width=2.0)
    x, y = res.artists["errors"][0].get_data()
    assert x[-1] == 45.0 and abs(y[-1]) > 2.0 and np.all(np.abs(y[:-1]) <= 2.0)
    assert "left the road at s = 45 m" in res.artists["errors"][0].get_label()
    assert len(res.artists["left_road"]) == 1


# -- results draw themselves ---------------------------------------------------------------

def test_qss_comparison_plots_itself(steer_ramp_comparison):
    cmp = steer_ramp_comparison
    fig, ax = plt.subplots()
    cplt = cmp.plot(ax=ax, outputs="r")
    assert cplt.ax is ax
    np.testing.assert_array_equal(cplt.artists["error"][0].get_ydata(), cmp["r"].error)
    # by default the chapter's three outputs, a panel each (Figs. 1.6-1.8)
    assert [a.get_ylabel() for a in cmp.plot().axes[:, 0]] == [
        "$v_y$ [m/s]", "$r$ [rad/s]", "$a_y$ [m/s^2]"]


def test_laziness_map_plots_itself():
    lmap = _small_lazy_map()
    cplt = lmap.plot()
    np.testing.assert_array_equal(cplt.artists["max_error"].get_array(), lmap.max_error)
    np.testing.assert_array_equal(cplt.artists["deviation_time"].get_array(),
                                  lmap.deviation_time)


def test_handling_diagram_plots_itself():
    d = handling_diagram(FIALA, 20.0, n=21)
    cplt = d.plot()
    np.testing.assert_allclose(cplt.lines[0, 0][0].get_ydata(), np.degrees(d.delta_minus_l_kappa))
    assert cplt.artists["limit"][0].get_xdata()[0] == d.a_y_limit


def test_handling_plots_its_steady_state_responses():
    v = np.linspace(2.0, 30.0, 8)
    cplt = handling(CAR).plot(v_x=v, outputs=("beta",))
    np.testing.assert_allclose(cplt.lines[0, 0][0].get_ydata(),
                               steady_state_gains(CAR, v, output="beta"))


def test_icr_map_and_tangent_point_plot_themselves():
    m = icr_map(CAR, np.array([10.0, 20.0]), np.radians([1.0, 2.0]))
    cplt = m.plot()
    np.testing.assert_array_equal(cplt.artists["constant_steer"][1].get_xdata(), m.y_0[:, 1])
    curve = tangent_point_curve(CAR, np.linspace(1.0, 30.0, 8))
    np.testing.assert_allclose(curve.plot().artists["curve"][0].get_ydata(), curve.x_0)


# -- the figure fixes of issue 17 ----------------------------------------------------------

def test_oversteer_pole_locus_labels_do_not_overlap():
    res = plot_pole_locus(OVERSTEER, np.linspace(5.0, 1.3 * handling(OVERSTEER).critical_speed,
                                                 60))
    shown = [t.get_text() for t in res.artists["labels"] if t.get_visible()]
    assert shown == ["10 m/s", "20 m/s", "30 m/s"]  # none left out ...
    assert _overlapping_texts(res.figure, _renderer(res.figure)) == []  # ... none covered


def test_bode_family_legend_covers_no_curve():
    res = plot_bode_family(CAR, omega=np.geomspace(0.1, 100.0, 60))
    renderer = _renderer(res.figure)
    box = res.legend[0, 0].get_window_extent(renderer)
    assert res.figure.bbox.containsx(box.x1) and res.figure.bbox.containsy(box.y0)  # shown
    for lines in res.lines.flat:
        for line in lines:
            xy = line.get_transform().transform(line.get_xydata())
            assert not box.count_contains(xy), line.get_label()
    assert _layout(res.figure, renderer) == []  # the same draw


def test_icr_zoom_lines_cross_no_title():
    # Fig. 1.19's layout: a path along the whole map, a zoom panel beside it.
    v, d = np.array([5.0, 10.0, 20.0, 30.0]), np.radians([1.0, 2.0, 3.0])
    m = icr_map(CAR, v, d)
    res = plot_icr_map(m, paths=[{"x_0": m.x_0[:, 1], "y_0": m.y_0[:, 1], "label": "path"}])
    renderer = _renderer(res.figure)
    titles = [a.title.get_window_extent(renderer) for a in res.axes.flat]
    (box,) = res.artists["zoom_box"]
    connectors = [c for c in box.connectors if c.get_visible()]
    assert connectors  # the zoom is indicated ...
    for c in connectors:  # ... below the titles
        assert not any(c.get_window_extent(renderer).overlaps(t) for t in titles)


def test_handling_diagram_gradient_axis_is_not_squashed_by_the_limit():
    d = handling_diagram(FIALA, 20.0, n=41)
    res = plot_handling_diagram(d)
    grad_ax = res.axes[1, 0]
    low, high = grad_ax.get_ylim()
    g = np.degrees(d.understeer_gradient)
    below = np.abs(d.a_y) <= 0.9 * d.a_y_limit
    assert np.all((g[below] >= low) & (g[below] <= high))  # the curve away from the limit
    assert g.max() > 2 * high  # the spike at the limit leaves the axis ...
    label = res.artists["gradient"][0].get_label()
    assert f"to {g.max():.3g}" in label  # ... and the legend says how far
    assert res.artists["linear"][0].get_label().endswith("deg/(m/s$^2$)")  # K l has a unit


def test_linear_handling_diagram_keeps_its_constant_gradient_in_view():
    d = handling_diagram(CAR, 20.0, n=11)
    res = plot_handling_diagram(d)
    low, high = res.axes[1, 0].get_ylim()
    k_l = np.degrees(CAR.stability_factor * CAR.wheelbase)
    assert low < k_l < high and "off the axis" not in res.artists["gradient"][0].get_label()


@pytest.mark.parametrize("rate, size", [(True, True), (False, True), (True, False)])
def test_laziness_map_title_says_the_claims_in_words(rate, size):
    lmap = _small_lazy_map(rate, size)
    assert lmap.claims == {"smaller_rate_lazier": rate, "smaller_magnitude_shorter": size}
    title = plot_laziness_map(lmap).figure.get_suptitle()
    assert "True" not in title and "False" not in title
    assert ("a smaller rate is lazier" in title) == rate
    assert ("a smaller rate is not lazier" in title) == (not rate)
    assert ("a smaller magnitude does stay" in title) == size


def _drawn_by_the_cli(monkeypatch):
    """The figures a CLI ``--plot`` would write (drawn, not saved)."""
    from lazyveh_ctrl import cli

    drawn = []
    monkeypatch.setattr(cli, "_save_figure", lambda draw, path: drawn.append(draw()))
    return cli, drawn


def test_follow_plot_names_plant_feedback_verdict_and_draws_the_lane(mismatch_run,
                                                                     monkeypatch):
    cli, drawn = _drawn_by_the_cli(monkeypatch)
    run = mismatch_run
    peak = float(np.nanmax(np.abs(run.cross_track_error)))
    cli._plot_follow(run, "unused.png", 2.0 * peak)
    cli._plot_follow(run, "unused.png", 0.5 * peak)
    for fig, bound in zip(drawn, (2.0 * peak, 0.5 * peak), strict=True):
        map_ax, error_ax = fig.axes[:2]
        assert "plant stiff front (linear tire), controller model chapter" in map_ax.get_title()
        assert "static law, no feedback" in map_ax.get_title()
        lane = [line.get_ydata()[0] for line in error_ax.get_lines()[2:4]]
        assert lane == [-bound, bound]
        assert _layout(fig) == []
    assert f"on the road (|error| <= {2 * peak:g} m)" in drawn[0].axes[1].get_title()
    assert "LEFT THE ROAD at s = " in drawn[1].axes[1].get_title()


def test_follow_plot_of_the_map_alone_says_the_verdict(mismatch_run):
    res = plot_road_following(mismatch_run, ax=plt.subplots()[1], lane_half_width=1e-3)
    assert res.axes.shape == (1, 1) and "LEFT THE ROAD" in res.ax.get_title()


def test_maneuver_plot_is_titled_with_the_car_and_the_maneuver(steer_ramp_comparison,
                                                               monkeypatch):
    cli, drawn = _drawn_by_the_cli(monkeypatch)
    cli._plot_maneuver(steer_ramp_comparison, "unused.png")
    (fig,) = drawn
    m = steer_ramp_comparison.maneuver
    assert m.name and m.name in fig.get_suptitle() and "chapter" in fig.get_suptitle()
    assert len(fig.axes) == 3
    assert _layout(fig) == []
    # one output, as the report's Figs. 1.6-1.8: the title still fits
    assert _layout(plot_qss_comparison(steer_ramp_comparison, "v_y").figure) == []


def test_qss_comparison_in_given_axes_leaves_the_title_to_the_caller(steer_ramp_comparison):
    fig, ax = plt.subplots()
    plot_qss_comparison(steer_ramp_comparison, "a_y", ax=ax)
    assert fig.get_suptitle() == ""


def test_monte_carlo_panel_says_when_every_car_left_the_road():
    from lazyveh_ctrl.report import figures, studies

    road = roads.chapter_road_2()
    speeds = studies.chapter_speeds()
    fig = figures._monte_carlo(True, {"static": np.r_[np.full(19, 5.0), np.nan],
                                      "static + lqr": np.linspace(0.1, 0.5, 20)}, road, speeds)
    left, kept = fig.axes
    assert not left.axison and not left.patches  # no empty 0-1 axis ...
    assert any("all 20 plants left the road" in t.get_text() for t in left.texts)  # ... but why
    assert left.get_title().startswith("static: 0 of 20 on the road")
    assert kept.patches and kept.get_title().startswith("static + lqr: 20 of 20 on the road")
    assert f"{road.name} at {speeds.monte_carlo:.3g} m/s" in fig.get_suptitle()
    assert _layout(fig) == []
