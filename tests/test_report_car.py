"""The report of a car other than the chapter's: a study of that car, not a verdict.

One quick report of the oversteer preset runs per module, with one of its
figures (every study runs; the figures of the chapter car are checked in
``tests/test_report.py``). The tangent and critical speeds the tests check
against are found here independently: root finding on ``ct.dcgain`` and on
the poles of :func:`lazyveh_ctrl.lateral_plant`, not the closed forms the
library uses.
"""

from __future__ import annotations

import dataclasses
import html
import math
import re

import control as ct
import numpy as np
import pytest
from scipy import optimize

from lazyveh_ctrl import Vehicle, lateral_plant, report
from lazyveh_ctrl.errors import OptionError
from lazyveh_ctrl.report import figures, studies

_KEEP = ("fig_1_27_speed_effect_sideslip.png",)


@pytest.fixture(scope="module")
def oversteer():
    return Vehicle.from_preset("oversteer-demo")


@pytest.fixture(scope="module")
def run(tmp_path_factory, oversteer):
    """The oversteer car's quick report with the chapter car's column, one figure drawn."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(figures, "FIGURES", tuple(f for f in figures.FIGURES if f.file in _KEEP))
        return report.reproduce(oversteer, out=tmp_path_factory.mktemp("car"), quick=True,
                                progress=False, compare_chapter=True)


@pytest.fixture(scope="module")
def rows(run):
    return {r.key: r for r in run.car_rows}


def tangent_speed(car) -> float:
    """Independent path: the speed where the DC gain delta -> beta of the plant is 0."""
    def beta(v):
        plant = lateral_plant(car, v)
        return float(np.ravel(ct.dcgain(plant))[plant.output_labels.index("beta")])

    return optimize.brentq(beta, 1.0, min(0.99 * critical_speed(car), 200.0), xtol=1e-13)


def critical_speed(car) -> float:
    """Independent path: the speed where the largest real part of the plant's poles is 0."""
    def top(v):
        return float(np.max(lateral_plant(car, v).poles().real))

    grid = np.linspace(1.0, 200.0, 400)
    values = np.array([top(v) for v in grid])
    if not np.any(values >= 0):
        return math.inf
    i = int(np.argmax(values >= 0))
    return optimize.brentq(top, grid[i - 1], grid[i], xtol=1e-12)


def _all_speeds(node):
    """Every ``v_x`` value in a ``numbers.json`` tree (scalars and series)."""
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "v_x" and v is not None:
                yield from np.ravel(np.asarray(v, dtype=float)).tolist()
            else:
                yield from _all_speeds(v)
    elif isinstance(node, list):
        for v in node:
            yield from _all_speeds(v)


# -- no verdicts ------------------------------------------------------------------------
def test_the_report_of_another_car_judges_nothing_against_the_chapter(run):
    assert run.basis == "car" and run.numbers["basis"] == "car"
    assert run.rows == [] and run.car_rows
    md = (run.out / "report.md").read_text()
    page = (run.out / "index.html").read_text()
    for text in (md, page):
        assert "reproduces" not in text and "does not reproduce" not in text
        assert "Verdicts" not in text and "verdict" not in text
        assert "study of a car: oversteer-demo" in text
    header = run.car_rows[0].header()
    assert header == ["quantity", "this car", "chapter car", "note"]
    assert "| " + " | ".join(header) + " |" in md
    assert all(len(r.cells()) == len(header) for r in run.car_rows)
    summary = run.summary
    assert summary["basis"] == "car"
    assert summary["table"] == [r.to_dict() for r in run.car_rows]
    for r in summary["table"] + run.numbers["table"]:
        assert "verdict" not in r and "chapter_car" in r, r["key"]


def test_the_page_of_a_car_has_its_speeds_after_its_numbers(run):
    page = (run.out / "index.html").read_text()
    sections = re.findall(r"<section id='([^']+)'>", page)
    assert sections[:3] == ["numbers", "speeds", "standard"] and "verdicts" not in sections
    assert "roads" in sections and "maneuvers" not in sections  # one figure, in its part
    contents = page[page.index("<nav"):page.index("</nav>")]
    assert all(f"href='#{s}'" in contents for s in sections)
    for note in run.speeds.notes:
        assert f"<li>{html.escape(note)}</li>" in page


def test_the_report_of_a_car_has_its_standard_tests(run, oversteer):
    """The "Standard tests" section (issue 21): the car's sheet, in numbers.json too; the
    ISO 4138 gradient of the linear oversteer car is K l of eq. (1.31)."""
    sheet = run.numbers["standard_tests"]
    assert [t["test"] for t in sheet] == ["iso7401-step", "iso7401-sine", "iso4138",
                                          "fmvss126"]
    k_l = oversteer.stability_factor * oversteer.wheelbase
    assert sheet[2]["metrics"]["understeer_gradient"] == pytest.approx(k_l, rel=1e-3)
    md = (run.out / "report.md").read_text()
    assert "## Standard tests" in md and "### fmvss126: FMVSS 126" in md
    assert f"| understeer_gradient | {sheet[2]['metrics']['understeer_gradient']:.4g} |" in md


def test_the_chapter_column_is_optional_and_is_the_chapter_cars_value(rows):
    row = rows["tangent_speed"]
    assert row.compared
    assert row.chapter_car == pytest.approx(tangent_speed(Vehicle.from_preset("chapter")),
                                            rel=1e-9)
    plain = dataclasses.replace(row, compared=False)
    assert plain.header() == ["quantity", "this car", "note"]
    assert len(plain.cells()) == 3 and "chapter_car" not in plain.to_dict()
    # a row at a speed the chapter car ran differently says at which
    s_a = rows["S_a_3"]
    assert s_a.chapter_cell().endswith("(at 25 m/s)")
    assert "(at" not in rows["stability_factor"].chapter_cell()


# -- the car's own speeds ---------------------------------------------------------------
def test_fig_1_27_runs_about_the_cars_own_tangent_speed(run, rows, oversteer):
    v_t = tangent_speed(oversteer)
    assert rows["tangent_speed"].value == pytest.approx(v_t, rel=1e-9)
    effect = run.numbers["studies"]["speeds"]["road1_effect"]
    assert effect == pytest.approx([v_t * 2 / 3, v_t, v_t * 4 / 3], rel=1e-9)
    runs = run.numbers["studies"]["speed_effect_road1"]
    assert sorted(r["v_x"] for r in runs.values()) == pytest.approx(effect, rel=1e-12)
    assert rows["road1_beta_end_1"].speed == pytest.approx(v_t, rel=1e-9)
    assert rows["road1_beta_end_1"].value == pytest.approx(0.0, abs=1e-9)  # beta = 0 at v_t
    assert rows["road1_beta_end_0"].value > 0 > rows["road1_beta_end_2"].value
    assert rows["road1_beta_end_1"].chapter_speed == pytest.approx(15.0, rel=1e-9)
    caption = next(f.caption for f in run.figures if f.chapter == "1.27")
    assert caption.startswith(f"Road 1 at {effect[0]:.3g}, {v_t:.3g} and {effect[2]:.3g} m/s")


def test_no_run_of_an_oversteer_car_reaches_its_critical_speed(run, oversteer):
    v_c = critical_speed(oversteer)
    assert v_c < studies.CHAPTER_TOP_SPEED  # the chapter's speeds would not do
    speeds = run.speeds
    assert speeds.all()[-1] == pytest.approx(studies.CRITICAL_FRACTION * v_c, rel=1e-9)
    every = list(_all_speeds(run.numbers))
    assert len(every) > 20 and max(every) < studies.CRITICAL_FRACTION * v_c * (1 + 1e-12)
    # the mismatched plant of the feedback study is another car, with a lower v_c
    plant_v_c = critical_speed(studies.mismatched_plant(oversteer))
    assert speeds.mismatch == pytest.approx(studies.CRITICAL_FRACTION * plant_v_c, rel=1e-9)
    assert all(r["v_x"] == speeds.mismatch for r in run.numbers["feedback_mismatch"]["runs"])
    # every study ran: nothing skipped for the car, no figure a placeholder
    for key in ("scenario_pairs_qss", "merge_qss", "laziness_maps", "feedforward_laws",
                "feedback_mismatch", "monte_carlo"):
        assert run.numbers[key] is not None, key
    assert not any("critical speed" in line or "diverge" in line
                   for line in run.numbers["log"])
    assert [f.file for f in run.figures if not f.skipped] == list(_KEEP)
    # and the report says so
    md = (run.out / "report.md").read_text()
    assert "## Speeds" in md
    assert f"critical speed is v_c = {v_c:.4g} m/s" in md
    assert "Every run stays below 95 % of v_c" in md


def test_the_scaled_maneuvers_keep_the_chapters_recipe(run, oversteer):
    """Maneuver 1 at scaled speeds: the steer gives a_y,max at its top speed (eq. 1.71)."""
    from lazyveh_ctrl.maneuvers import A_X_MAX, CHAPTER_A_Y_MAX

    m1 = run.numbers["studies"]["maneuver_1"]
    v0, v1 = run.speeds.maneuver_1
    assert v1 / v0 == pytest.approx(25.0 / 10.0, rel=1e-12)
    assert m1["v_x"] == pytest.approx([v0, v1, v1, v0, v0], rel=1e-12)
    assert np.diff(m1["time"])[0] == pytest.approx((v1 - v0) / A_X_MAX, rel=1e-12)
    plant = lateral_plant(oversteer, v1)
    s_a = float(np.ravel(ct.dcgain(plant))[plant.output_labels.index("a_y")])
    assert m1["delta"][0] * s_a == pytest.approx(CHAPTER_A_Y_MAX, rel=1e-9)
    m2 = run.numbers["studies"]["maneuver_2"]
    assert m2["v_x"] == pytest.approx([run.speeds.maneuver_2] * 3, rel=1e-12)


def test_an_understeer_car_keeps_the_chapters_speeds_but_its_own_tangent_speed():
    chapter = studies.chapter_speeds()
    for name in ("bmw-5-series", "cadillac-srx"):
        car = Vehicle.from_preset(name)
        s = studies.car_speeds(car, studies.handling(car))
        assert s.basis == "car" and s.scale == 1.0
        assert (s.maneuver_1, s.maneuver_2, s.road1, s.road2, s.top) == (
            chapter.maneuver_1, chapter.maneuver_2, chapter.road1, chapter.road2, chapter.top)
        v_t = tangent_speed(car)
        assert s.road1_effect == pytest.approx([v_t * r for r in (2 / 3, 1, 4 / 3)], rel=1e-9)
        assert "no critical speed" in s.notes[0]


def test_the_rule_gives_the_chapters_own_speeds_for_its_car(chapter_car):
    """The chapter's speeds are what the car rule picks for the chapter's car."""
    rule = studies.car_speeds(chapter_car, studies.handling(chapter_car))
    chapter = studies.chapter_speeds()
    for field in ("steady_state", "maneuver_1", "maneuver_2", "top", "road1", "road1_effect",
                  "road2", "mismatch", "monte_carlo"):
        assert np.asarray(getattr(rule, field)) == pytest.approx(
            np.asarray(getattr(chapter, field)), rel=1e-12), field


def test_which_car_is_the_chapters(chapter_car):
    renamed = chapter_car.replace(name="my copy", source="a file of mine")
    assert studies.is_chapter_vehicle(renamed)
    assert not studies.is_chapter_vehicle(chapter_car.replace(mass=1001.0))


def test_bad_options(tmp_path, chapter_car):
    with pytest.raises(OptionError, match="compare_chapter must be one of False, True; "
                                          "got 'yes'"):
        report.reproduce(chapter_car, out=tmp_path / "x", compare_chapter="yes")
    assert not (tmp_path / "x").exists()
    with pytest.raises(OptionError, match="basis must be one of 'chapter', 'car'; got 'mine'"):
        studies.Results(chapter_car, basis="mine")


# -- issue 18, "The own-car report for unusual but valid cars": each study or figure that
# cannot run for such a car gives its reason (a LazyVehError, so the report marks it
# skipped and writes the rest); tested on the study and figure functions directly.
def _low_critical_speed_car() -> Vehicle:
    """Oversteer, v_c about 4.7 m/s: its top speed (95 % of v_c) is below 5 and 10 m/s."""
    return Vehicle(mass=2000.0, a1=3.0, a2=0.3, yaw_inertia=3000.0,
                   cornering_stiffness_front=1e5, cornering_stiffness_rear=1.2e4,
                   name="low v_c")


def _results(car: Vehicle) -> studies.Results:
    from lazyveh_ctrl.report import run as report_run

    return studies.Results(car, True, {n: report_run._guarded(s)
                                       for n, s in studies.STUDIES.items()}, basis="car")


def _figure(file: str) -> figures.Figure:
    return next(f for f in figures.FIGURES if f.file == file)


def test_the_own_car_report_for_unusual_but_valid_cars_an_empty_icr_map():
    """An ICR map with no speed is a reason (was IndexError); the study finds speeds."""
    from lazyveh_ctrl.errors import LazyVehError
    from lazyveh_ctrl.maps import icr_map
    from lazyveh_ctrl.plotting import plot_icr_map
    from lazyveh_ctrl.report import run as report_run

    car = _low_critical_speed_car()
    v_c = critical_speed(car)
    assert 4.0 < v_c < 5.0 / 0.95
    empty = icr_map(car, np.arange(5.0, 0.95 * v_c, 5.0), np.radians([1.0, 2.0]))
    with pytest.raises(LazyVehError, match="no point to plot: 0 speeds x 2 steer angles"):
        plot_icr_map(empty)
    results = _results(car)
    speeds = results["icr_map"].V[:, 0]
    assert speeds.tolist() == pytest.approx([0.475 * v_c, 0.95 * v_c], rel=1e-9)
    fig, skipped = report_run._draw(_figure("fig_1_17_icr_map.png"), results, [])
    assert skipped == "" and [t.get_text() for t in fig.axes[0].texts][:2] == [
        f"{v:g} m/s" for v in speeds]


def test_the_own_car_report_for_unusual_but_valid_cars_bode_below_a_low_critical_speed():
    """v_c below 10.5 m/s: the Bode family runs below it (was IndexError in ct.bode_plot)."""
    from lazyveh_ctrl.errors import LazyVehError
    from lazyveh_ctrl.plotting import plot_bode_family
    from lazyveh_ctrl.report import run as report_run

    car = _low_critical_speed_car()
    with pytest.raises(LazyVehError, match="at least one speed"):
        plot_bode_family(car, [])
    fig, skipped = report_run._draw(_figure("extra_bode_family.png"), _results(car), [])
    assert skipped == ""
    labels = [line.get_label() for line in fig.axes[0].get_lines()
              if not line.get_label().startswith("_")]
    top = 0.95 * critical_speed(car)
    assert labels == [f"v_x = {top * k / 6:g} m/s" for k in (2, 3, 4, 5, 6)]
    assert figures._bode_speeds(26.0) == [10.0, 15.0, 20.0, 25.0]  # the usual ones kept


def test_the_own_car_report_for_unusual_but_valid_cars_a_tiny_very_stiff_car(monkeypatch):
    """The laziness limit of a tiny, very stiff car is skipped with the reason, at once.

    "At once" is checked, not timed: the study runs no simulation of the car
    (a spy on ``laziness.simulate_nonlinear`` and ``simulation.simulate`` counts none).
    """
    from lazyveh_ctrl import laziness, simulation

    ran = []
    for module, name in ((laziness, "simulate_nonlinear"), (laziness, "simulate"),
                         (simulation, "simulate")):
        monkeypatch.setattr(module, name, lambda *a, _n=name, **k: ran.append(_n))
    tiny = Vehicle(mass=100.0, a1=0.05, a2=0.05, yaw_inertia=10.0,
                   cornering_stiffness_front=1e7, cornering_stiffness_rear=1e7, name="tiny")
    reason = _results(tiny).failure("laziness_limit")
    assert ran == []
    # the decay-rate bound |A_11| + |A_22| of eq. (1.14) at 20 m/s, by hand
    rate = (2e7 / 100.0 + 2 * 0.05**2 * 1e7 / 10.0) / 20.0
    assert reason.startswith("laziness limit: the car is too stiff for the laziness limit")
    assert f"up to {rate:.3g} 1/s at 20 m/s" in reason
    assert f"at most {studies.LAZINESS_LIMIT_MAX_STEPS})" in reason
    chapter = Vehicle.from_preset("chapter")
    studies._check_not_stiff(chapter)  # the control: the chapter car runs


def test_the_own_car_report_for_unusual_but_valid_cars_at_the_edge_of_the_ranges():
    """A car at the edge of PARAMETER_RANGES has its speeds, so its studies run.

    The corners of the Monte Carlo box around it leave the ranges; they made
    the ``speeds`` study fail, and with it every study of the report.
    """
    edge = Vehicle.from_preset("chapter").replace(mass=100.0, yaw_inertia=165.0,
                                                  name="light")
    results = _results(edge)
    assert results.failure("speeds") == ""
    assert results["speeds"].monte_carlo == 22.0
    # nor the mismatched plant of the feedback study (C_a2 -20 % below its range)
    low = _results(_low_critical_speed_car())
    assert low.failure("speeds") == ""
    k = 2000.0 / 3.3**2 * (0.3 / 1.2e5 - 3.0 / 9.6e3)  # its K by hand, eq. (1.31)
    assert low["speeds"].mismatch == pytest.approx(
        min(low["speeds"].road2, 0.95 * math.sqrt(-1.0 / k)), rel=1e-12)
