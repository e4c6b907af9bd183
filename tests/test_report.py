"""Tests for ``lazyveh_ctrl.report`` and ``lazyveh-ctrl reproduce``.

The session's one quick reproduction (``quick_report`` in tests/conftest.py, about
8 CPU-s) runs with the layout of each figure checked as it is saved, and the table
once more on its own; everything else runs on stubs. The report of another car is tested in
``tests/test_report_car.py``.

The printed values come from the report's data file
(``lazyveh_ctrl/presets/chapter_printed.toml``); the computed values are
checked against independent paths (``ct.dcgain`` of the plant, the built
road's geometry, another simulation engine), never against a copy of the
code that computes them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math
import re
from html.parser import HTMLParser
from pathlib import Path

import control as ct
import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, lateral_plant, report, roads, simulate
from lazyveh_ctrl.cli import main
from lazyveh_ctrl.errors import LazyVehError
from lazyveh_ctrl.maneuvers import A_X_MAX
from lazyveh_ctrl.plant import critical_speeds
from lazyveh_ctrl.report import figures, numbers, studies, table

DOCS = Path(__file__).resolve().parents[1] / "docs"
PRINTED = report.chapter_printed()
# ERRATA, "claims to check, not to match": the model does not give these.
NOT_REPRODUCED = {"m1_ay_error_acceleration", "m1_ay_error_max", "m1_ay_error_relative",
                  "m1_vy_shift", "road1_max_error", "road2_max_error",
                  "road1_icr_deviation_least_at_15"}


from _layout import _UNIT, _layout_problems  # noqa: E402  (tests/ is on sys.path)


@pytest.fixture(scope="module")
def _quick(quick_report):
    """The session's one quick reproduction (conftest.py), with each figure's layout."""
    return quick_report


@pytest.fixture(scope="module")
def quick_run(_quick):
    return _quick[0]


@pytest.fixture(scope="module")
def rows():
    return report.reproduction_table()


@pytest.fixture(scope="module")
def by_key(rows):
    return {r.key: r for r in rows}


def dcgain(car, v_x):
    """Independent path: G(0) of the lateral plant, by output name."""
    plant = lateral_plant(car, v_x)
    return dict(zip(plant.output_labels, np.ravel(ct.dcgain(plant)), strict=True))


# -- the run ---------------------------------------------------------------------------
def test_every_chapter_figure_is_written(quick_run):
    files = {f.file for f in quick_run.figures}
    assert set(report.CHAPTER_FIGURES.values()) <= files
    numbers_ = sorted(float(n.split(".")[1]) for n in report.CHAPTER_FIGURES)
    assert numbers_ == list(range(5, 28))
    for f in quick_run.figures:
        path = quick_run.out / f.file
        assert path.stat().st_size > 1000, f.file
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert not f.skipped, (f.file, f.skipped)
    extras = [f for f in quick_run.figures if f.chapter is None]
    for word in ("pole_locus", "bode", "laziness_map", "feedforward", "mismatch",
                 "monte_carlo"):
        assert any(word in f.file for f in extras), word


def test_no_text_overlaps_and_every_axis_names_its_unit(_quick):
    """Every figure of the report as saved: no two texts overlap, every axis has a unit."""
    result, _, layout = _quick
    assert set(layout) == {f.file for f in result.figures}
    assert {f: p for f, p in layout.items() if p} == {}


def test_the_layout_check_finds_overlaps_and_missing_units():
    """The check above can fail: crowded texts, a rotated label, an axis with no unit."""
    import matplotlib.pyplot as plt

    fig, (ax, other) = plt.subplots(1, 2, sharey=True, figsize=(12.8, 4.8))
    ax.plot([0, 1], [0, 1])
    other.plot([0, 1], [1, 0])
    ax.set_xlabel("speed")
    ax.set_ylabel("y [m]")
    other.set_xlabel("x (m/s)")  # its y axis is shared, labelled on the left
    ax.text(0.5, 0.5, "first label")
    ax.text(0.55, 0.5, "second label")
    ax.text(0.1, 0.1, "a long rotated text here", rotation=30, fontsize=14)
    ax.text(0.45, 0.12, "beside", fontsize=8)  # off the rotated box, inside its upright box
    found = {}
    fig.canvas.mpl_connect("draw_event",
                           lambda event: found.update(p=_layout_problems(fig, event.renderer)))
    fig.savefig(io.BytesIO(), dpi=90, bbox_inches="tight")
    assert found["p"] == ["axes 0: 'first label' overlaps axes 0: 'second label'",
                          "no unit: axes 0: x label 'speed'"]
    assert not _UNIT.search("cross-track error (left +)") and _UNIT.search("beta [-]")


def test_a_figure_is_written_as_savefig_tight_would(tmp_path):
    """The report's one-draw PNG is the picture of ``savefig(bbox_inches="tight")``.

    Both for a figure inside its canvas (cropped from the one draw) and for one
    drawing beyond it (saved by savefig).
    """
    import matplotlib.pyplot as plt
    from PIL import Image

    from lazyveh_ctrl.report import run

    def figure(outside):
        fig, ax = plt.subplots(figsize=(3, 2), layout="constrained")
        ax.plot([0, 1, 3], [0, 2, 1])
        ax.set(title="a title", xlabel="t [s]", ylabel="y [m]")
        if outside:
            fig.text(1.05, 0.5, "beyond the canvas")
        return fig

    for outside in (False, True):
        tight, once = tmp_path / f"tight{outside}.png", tmp_path / f"once{outside}.png"
        figure(outside).savefig(tight, dpi=run._DPI, bbox_inches="tight")
        run._save_figure(figure(outside), once, run._QUICK_PNG)
        a, b = (np.asarray(Image.open(p).convert("L"), dtype=float) / 255 for p in (tight, once))
        assert abs(a.shape[0] - b.shape[0]) <= 1 and abs(a.shape[1] - b.shape[1]) <= 1
        h, w = min(a.shape[0], b.shape[0]), min(a.shape[1], b.shape[1])
        assert np.mean(np.abs(a[:h, :w] - b[:h, :w])) < 0.02, outside
        assert Image.open(once).info["dpi"] == Image.open(tight).info["dpi"]
    assert b.shape[1] > 1.3 * figure(False).get_figwidth() * run._DPI  # the text beyond


def test_numbers_json_holds_the_table_and_every_study(quick_run, rows):
    data = json.loads((quick_run.out / "numbers.json").read_text())
    assert data == quick_run.numbers
    assert data["quick"] is True
    assert data["vehicle"]["mass"] == 1000.0
    assert "figures" not in data and "wall_time" not in data  # not numbers of the car
    assert data["table"] == [r.to_dict() for r in rows]  # the table does not depend on quick
    mc = data["monte_carlo"]
    assert mc["n"] == 16 and len(mc["static"]["samples"]) == 16
    assert mc["static + lqr"]["max"] < mc["static"]["max"]
    assert data["studies"]["handling"]["tangent_speed"] == pytest.approx(15.0)
    for key in ("merge_qss", "scenario_pairs_qss", "laziness_maps", "feedforward_laws",
                "feedback_mismatch"):
        assert data[key], key
    assert set(data["scenario_pairs_qss"]) == {"fig_1_19", "fig_1_20", "fig_1_21", "fig_1_22"}
    # The shared road runs are one study: the Fig. 1.24 run is the 20 m/s speed-effect run.
    assert data["studies"]["follow1"] == data["studies"]["speed_effect_road1"]["20"]
    assert data["feedforward_laws"]["chapter-road-2"]["static"] == data["studies"]["follow2"]


def test_report_pages_reference_every_figure(quick_run):
    md = (quick_run.out / "report.md").read_text()
    page = (quick_run.out / "index.html").read_text()
    for f in quick_run.figures:
        assert f"]({f.file})" in md
        assert f"href='{f.file}'" in page
    assert page.count("data:image/png;base64,") == len(quick_run.figures)
    for header in ("quantity", "chapter value", "computed", "relative difference", "note"):
        assert header in md and header in page


#: A start tag as HTML writes it: attributes each after whitespace, values quoted or
#: bare. html.parser itself is lenient (it reads ``alt='x'src='y'`` as two attributes).
_ATTRIBUTE = r"""\s+[^\s"'>/=]+(?:\s*=\s*(?:"[^"]*"|'[^']*'|[^\s"'=<>`]+))?"""
_START_TAG = re.compile(rf"<[a-zA-Z][a-zA-Z0-9]*((?:{_ATTRIBUTE})*)\s*/?>\Z")
_VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source",
         "track", "wbr"}


class _Page(HTMLParser):
    """The structure of a report page: anchors, links, sections, contents, images.

    And its well-formedness: every start tag written as HTML writes it (its
    attributes separated by whitespace, each parsed), every element closed in
    order, every image with a non-empty ``alt`` and ``src``; ``problems`` lists
    what is not.
    """

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.ids, self.links, self.nav_links, self.sections, self.tables = [], [], [], [], []
        self.images, self.scripts, self.figures = [], 0, []
        self.problems: list[str] = []
        self._open: list[tuple[str, str]] = []  # (tag, id) of the open sections, nav, a
        self._elements: list[str] = []  # every open non-void element
        self.feed(text)
        self.close()
        if self._elements:
            self.problems.append(f"unclosed at the end: {self._elements}")

    def _inside(self, tag):
        return [i for t, i in self._open if t == tag]

    def _check_start_tag(self, tag, attrs):
        text = self.get_starttag_text()
        match = _START_TAG.match(text)
        if match is None:
            self.problems.append(f"malformed start tag {text[:80]!r}")
        elif len(re.findall(_ATTRIBUTE, match.group(1))) != len(attrs):
            self.problems.append(f"attributes of {text[:80]!r} not each parsed")
        if len({k for k, _ in attrs}) != len(attrs):
            self.problems.append(f"repeated attribute in {text[:80]!r}")
        a = dict(attrs)
        if tag == "img" and not (a.get("alt") and a.get("src")):
            self.problems.append(f"img without alt or src: {text[:80]!r}")
        if tag not in _VOID:
            self._elements.append(tag)

    def handle_endtag(self, tag):
        if tag in _VOID:
            self.problems.append(f"end tag of the void element {tag}")
        elif not self._elements or self._elements[-1] != tag:
            self.problems.append(f"</{tag}> closes {self._elements[-1:] or 'nothing'}")
        else:
            self._elements.pop()
        self._close_structure(tag)

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)
        if tag not in _VOID:
            self._elements.pop()

    def handle_starttag(self, tag, attrs):
        self._check_start_tag(tag, attrs)
        a = dict(attrs)
        if "id" in a:
            self.ids.append(a["id"])
        if tag == "script":
            self.scripts += 1
        if tag == "section":
            self.sections.append(a.get("id"))
        if tag == "figure":
            self.figures.append(a.get("id"))
        if tag == "table":
            self.tables.append((self._inside("section") or [None])[-1])
        if tag == "a" and "href" in a:
            self.links.append(a["href"])
            if self._inside("nav"):
                self.nav_links.append(a["href"])
        if tag == "img":
            self.images.append((a.get("src", ""), (self._inside("a") or [None])[-1]))
        if tag in ("section", "nav", "a"):
            self._open.append((tag, a.get("href") if tag == "a" else a.get("id")))

    def _close_structure(self, tag):
        if tag in ("section", "nav", "a"):
            for k in range(len(self._open) - 1, -1, -1):
                if self._open[k][0] == tag:
                    del self._open[k]
                    break


def check_page(out: Path, figure_files) -> _Page:
    """``index.html`` in ``out``: anchors resolve, contents list every section, no script."""
    page = _Page((out / "index.html").read_text(encoding="utf-8"))
    assert page.problems == []
    assert len(page.ids) == len(set(page.ids))
    assert [h for h in page.links if h.startswith("#") and h[1:] not in page.ids] == []
    # the contents list every section and every figure, in page order
    assert [h[1:] for h in page.nav_links if h[1:] in page.sections] == page.sections
    assert [h[1:] for h in page.nav_links if h[1:] in page.figures] == page.figures
    assert len(page.figures) == len(figure_files)
    # the number table first
    assert page.sections[0] == "numbers" and page.tables == ["numbers"]
    # every figure embedded, and linked to its full-size file, which exists
    assert len(page.images) == len(figure_files)
    assert all(src.startswith("data:image/png;base64,") for src, _ in page.images)
    assert sorted(link for _, link in page.images) == sorted(figure_files)
    files = [h for h in page.links if not h.startswith("#")]
    assert all((out / h).is_file() for h in files), files
    assert set(figure_files) <= set(files)
    # plain HTML and CSS: nothing from the network, no script
    assert page.scripts == 0 and not any("//" in h for h in files)
    return page


def test_report_page_has_contents_and_a_section_per_part(quick_run):
    page = check_page(quick_run.out, [f.file for f in quick_run.figures])
    parts = [anchor for anchor, _ in figures.PARTS]
    assert page.sections == ["numbers", "verdicts", *parts] + (
        ["log"] if quick_run.numbers["log"] else [])
    # each figure sits in the part of the chapter it belongs to, parts in the chapter's order
    by_part = {f.file: f.part for f in quick_run.figures}
    shown = [link for _, link in page.images]
    assert [by_part[f] for f in shown] == sorted((by_part[f] for f in shown), key=parts.index)
    assert by_part["fig_1_05_inputs_maneuver_1.png"] == "maneuvers"
    assert by_part["fig_1_13_surface_vy.png"] == "maps"
    assert by_part["fig_1_22_icr_steer_rate.png"] == "icr"
    assert by_part["fig_1_27_speed_effect_sideslip.png"] == "roads"
    assert by_part["extra_steady_state_responses.png"] == "steady-state"
    assert by_part["extra_monte_carlo.png"] == "beyond"


def test_the_page_check_can_fail(tmp_path):
    """A broken anchor, a missing figure file, a script and malformed HTML are each caught."""
    (tmp_path / "a.png").write_bytes(b"png")
    good = ("<nav><a href='#numbers'>n</a><a href='#fig-a'>a</a></nav><section id='numbers'>"
            "<table></table></section><figure id='fig-a'><a href='a.png'>"
            "<img alt='Fig. a: it&#x27;s \"a\"' src='data:image/png;base64,AA'></a></figure>")
    malformed = [good.replace("' src=", "'src="),  # the report's bug: no space after alt
                 good.replace("alt='Fig. a: it&#x27;s \"a\"' ", ""),  # no alt
                 good.replace("</a></figure>", "</figure>"),  # a left open
                 good.replace("<table></table>", "<table></tbody>"),
                 good.replace("<section id='numbers'>", "<section id='numbers' id='x'>")]
    for page in malformed:
        assert _Page(page).problems, page
    assert _Page(good).problems == []
    for page in (good, good.replace("#fig-a'", "#fig-b'"), good.replace("a.png", "b.png"),
                 good + "<script>1</script>", *malformed):
        (tmp_path / "index.html").write_text(page)
        if page is good:
            check_page(tmp_path, ["a.png"])
        else:
            with pytest.raises(AssertionError):
                check_page(tmp_path, ["a.png" if "b.png" not in page else "b.png"])


# -- the table against independent paths and the printed values ------------------------
def test_table_rows_are_the_data_file_rows(rows):
    assert [r.key for r in rows] == list(PRINTED)
    for r in rows:
        p = PRINTED[r.key]
        assert (r.quantity, r.chapter, r.unit, r.kind) == (p.quantity, p.printed, p.unit,
                                                            p.kind)
        assert p.reference and "{" not in r.note, r.key


def test_printed_digits_agree_with_the_computed_values(rows):
    """Each 'digits' row equals its printed value to half a unit of the last printed digit."""
    for r in rows:
        p = PRINTED[r.key]
        if p.kind == "digits":
            assert r.computed == pytest.approx(p.value, abs=p.half_unit * (1 + 1e-9)), r.key
        elif p.kind == "misprint":  # the library keeps the computed value
            assert abs(r.computed - p.value) > p.half_unit, r.key


def test_verdicts_of_the_chapter_car(rows):
    for r in rows:
        expected = {"info": "computed only", "misprint": "misprint"}.get(
            r.kind, "does not reproduce" if r.key in NOT_REPRODUCED else "reproduces")
        assert r.verdict == expected, (r.key, r.computed, r.chapter)
        if r.verdict == "does not reproduce":
            assert r.note, r.key


def test_steady_state_rows_match_the_dc_gain_of_the_plant(by_key, chapter_car):
    for key, v, name in (("S_a_25", 25.0, "a_y"), ("S_a_20", 20.0, "a_y"),
                         ("S_y_10", 10.0, "v_y"), ("S_r_10", 10.0, "r")):
        assert by_key[key].computed == pytest.approx(dcgain(chapter_car, v)[name],
                                                     rel=1e-12), key
    # S_kappa = 1 / (l (1 + K v^2)), eq. (1.40): K from the plant at 20 m/s
    g = dcgain(chapter_car, 20.0)
    k = (1.0 / (chapter_car.wheelbase * g["kappa"]) - 1.0) / 20.0**2
    assert by_key["stability_factor"].computed == pytest.approx(k, rel=1e-10)
    assert by_key["inverse_K"].computed == pytest.approx(1.0 / k, rel=1e-10)
    v_t = by_key["tangent_speed"].computed
    assert dcgain(chapter_car, v_t)["beta"] == pytest.approx(0.0, abs=1e-12)
    assert by_key["tangent_speed_squared"].computed == pytest.approx(v_t**2, rel=1e-12)


def test_maneuver_rows_follow_the_recipe_through_the_plant(by_key, chapter_car):
    a_y_max = PRINTED["a_y_max"].value  # the chapter's recipe value, eqs. (1.71), (1.74)
    d1, d2 = by_key["m1_delta"].computed, by_key["m2_delta_1"].computed
    assert d1 * dcgain(chapter_car, 25.0)["a_y"] == pytest.approx(a_y_max, rel=1e-12)
    assert d2 * dcgain(chapter_car, 20.0)["a_y"] == pytest.approx(a_y_max, rel=1e-12)
    g10 = dcgain(chapter_car, 10.0)
    assert by_key["m1_v_y0"].computed == pytest.approx(g10["v_y"] * d1, rel=1e-12)
    assert by_key["m1_r0"].computed == pytest.approx(g10["r"] * d1, rel=1e-12)
    assert by_key["m1_delta_deg"].computed == pytest.approx(math.degrees(d1), rel=1e-14)
    assert by_key["m2_t_1"].computed == pytest.approx(d2 / math.radians(1.0), rel=1e-12)


def test_a_y_max_row_is_the_simulated_a_y_not_the_recipe_constant(by_key, chapter_car):
    """The row is what the transient reaches (another engine agrees), compared with 4.91."""
    from lazyveh_ctrl.maneuvers import chapter_speed_ramp

    row = by_key["a_y_max"]
    m = chapter_speed_ramp(chapter_car)
    r = simulate(chapter_car, m, engine="scipy")
    assert row.computed == pytest.approx(np.interp(m.time[2], r.time, r.outputs["a_y"]),
                                         abs=1e-6)
    assert row.computed != PRINTED["a_y_max"].value  # not the constant itself
    assert row.computed == pytest.approx(0.5 * 9.81, abs=PRINTED["a_y_max"].half_unit * 2)
    assert row.verdict == "reproduces"


def test_road_rows_match_the_built_roads(by_key):
    """The construction rows are where the shipped road files put the joins and centres."""
    r1, r2 = roads.Road.from_preset("chapter-road-1"), roads.Road.from_preset("chapter-road-2")
    a, t0 = 200.0, -1.0  # eqs. (1.85)-(1.87): s = a (t - t0)
    assert r1.joins / a + t0 == pytest.approx(
        [by_key["road1_t1"].computed, by_key["road1_t2"].computed], abs=1e-9)
    assert r1.heading(r1.joins) == pytest.approx(
        [by_key["road1_theta1"].computed, by_key["road1_theta2"].computed], abs=1e-9)
    for i, s in enumerate((0.5 * r1.joins[0], r1.joins[1] + 1.0), start=1):
        assert r1.center_of_curvature(s) == pytest.approx(
            (by_key[f"road1_X_O{i}"].computed, by_key[f"road1_Y_O{i}"].computed), abs=1e-9)
    s_arc = 0.5 * (r2.joins[0] + r2.joins[1])
    assert r2.center_of_curvature(s_arc) == pytest.approx(
        (by_key["road2_X_O"].computed, by_key["road2_Y_O"].computed), abs=1e-9)
    assert r2.position(r2.joins[-1]) == pytest.approx((by_key["road2_X_end"].computed, 0.0),
                                                       abs=1e-9)
    assert by_key["road2_a_c"].computed == pytest.approx(22.0**2 * r2.curvature(s_arc))


def test_side_slip_rows_are_the_steady_state_on_the_arc(by_key, chapter_car):
    """At the end of road 1 (R2 = 80 m) the car is steady: beta = S_beta / S_kappa / R2."""
    for v in (10, 15, 20):
        g = dcgain(chapter_car, float(v))
        assert by_key[f"road1_beta_end_{v}"].computed == pytest.approx(
            g["beta"] / g["kappa"] / 80.0, rel=1e-6, abs=1e-12), v
    assert by_key["road2_max_a_y"].computed == pytest.approx(
        by_key["road2_a_c"].computed, rel=0.01)


def test_row_verdicts_follow_the_printed_digits():
    row = report.TableRow("x", "x", "0.036", 0.03649, "rad", "digits")
    assert row.reproduces
    assert not report.TableRow("x", "x", "0.036", 0.03651, "rad", "digits").reproduces
    assert report.TableRow("x", "x", "0.2", 0.19, "m", "bound").reproduces
    assert not report.TableRow("x", "x", "1", 1.3, "m", "about").reproduces
    assert report.TableRow("x", "x", "1", 1.2, "m", "about").reproduces
    assert report.TableRow("x", "x", "< 0", -0.1, "rad", "sign").reproduces
    assert report.TableRow("x", "x", "0", 0.0, "m/s", "digits").relative_difference is None
    skipped = report.TableRow("x", "x", "1", None, "m", "digits", "a note", "road 1: too fast")
    assert skipped.verdict == "skipped"
    assert skipped.cells()[4] == "skipped. road 1: too fast. a note"


def test_rows_sections_and_figures_name_known_studies():
    known = set(studies.STUDIES) | set(studies.BASE_INPUTS)
    names = ([r.study for r in table.ROWS + table.CAR_ROWS]
             + [i for s in numbers.SECTIONS for i in s.inputs]
             + [n for f in figures.FIGURES for n in f.needs])
    assert set(names) <= known
    used = set(names) | {i for s in studies.STUDIES.values() for i in s.inputs}
    assert set(studies.STUDIES) <= used  # no study runs for nothing
    assert len({f.file for f in figures.FIGURES}) == len(figures.FIGURES)


def test_the_table_does_not_depend_on_quick():
    """No study a row reads takes ``quick``; the Monte Carlo does (the check can fail)."""
    def takes_quick(name):
        s = studies.STUDIES[name]
        return "quick" in s.inputs or any(takes_quick(i) for i in s.inputs
                                          if i in studies.STUDIES)

    assert not [r.key for r in table.ROWS + table.CAR_ROWS if takes_quick(r.study)]
    assert takes_quick("monte_carlo") and takes_quick("laziness_map_steer")


# -- docs ----------------------------------------------------------------------------------
def test_doc_table_is_in_sync(rows):
    """docs/reproduction.md and the reST fragment are generated from the same rows.

    Regenerate them with ``lazyveh-ctrl reproduction-docs docs``.
    """
    md = (DOCS / "reproduction.md").read_text(encoding="utf-8")
    assert md == report.render_markdown_page(rows), (
        "docs/reproduction.md is stale: run `lazyveh-ctrl reproduction-docs docs`")
    rst = DOCS / "_generated" / "reproduction_table.rst"
    assert rst.read_text(encoding="utf-8") == report.render_rst_table(rows)
    assert not rst.read_text().lstrip().startswith(("=", "-"))  # no section title


def test_write_docs(tmp_path, rows):
    (tmp_path / "reproduction.md").symlink_to(tmp_path / "elsewhere.md")
    (tmp_path / "elsewhere.md").write_text("not the docs'")
    md, rst = report.write_docs(rows, tmp_path)
    assert md.read_text() == report.render_markdown_page(rows)
    assert rst.read_text().startswith(".. list-table::")
    # written whole beside the target, then renamed: a symlink is replaced, not followed
    assert not md.is_symlink() and (tmp_path / "elsewhere.md").read_text() == "not the docs'"
    assert sorted(p.name for p in tmp_path.rglob("*")) == [
        "_generated", "elsewhere.md", "reproduction.md", "reproduction_table.rst"]


def test_report_pages_escape_control_characters_in_the_name(rows):
    """A name holding a bidi override or a newline is shown escaped, never acted on."""
    from types import SimpleNamespace

    from lazyveh_ctrl.report.render import render_html, render_markdown

    car = SimpleNamespace(name="evil\u202eraC\n# not a heading")
    md = render_markdown(car, rows[:1], [], [], True, 1.0)
    assert md.splitlines()[0] == ("# lazyveh-ctrl reproduction report: "
                                  "'evil\\u202eraC\\n# not a heading'")
    page = render_html(car, rows[:1], [], [], True, 1.0, ".")
    assert "\u202e" not in md + page and "evil\\u202eraC" in page


def test_cli_reproduction_docs(tmp_path, capsys, monkeypatch, rows):
    monkeypatch.setattr(report, "reproduction_table", lambda: rows)
    assert main(["reproduction-docs", str(tmp_path)]) == 0
    written = capsys.readouterr().out.split()
    assert written == [str(tmp_path / "reproduction.md"),
                       str(tmp_path / "_generated" / "reproduction_table.rst")]
    assert (tmp_path / "reproduction.md").read_text() == report.render_markdown_page(rows)
    assert main(["reproduction-docs", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "nowhere" in err
    assert not (tmp_path / "nowhere").exists()


def test_reproduction_docs_writes_through_a_generated_folder_that_is_a_symlink(
        tmp_path, capsys, monkeypatch):
    """Issue 18: a ``_generated`` that is a symlink (or a file) is refused, nothing written."""
    monkeypatch.setattr(report, "reproduction_table", lambda: [])
    docs, elsewhere = tmp_path / "docs", tmp_path / "elsewhere"
    docs.mkdir()
    elsewhere.mkdir()
    (elsewhere / "reproduction_table.rst").write_text("not the docs'")
    (docs / "_generated").symlink_to(elsewhere, target_is_directory=True)
    for what in ("a symlink", "not a folder"):
        assert main(["reproduction-docs", str(docs)]) == 2
        out, err = capsys.readouterr()
        assert out == "" and len(err.splitlines()) == 1, err
        assert f"'{docs / '_generated'}' is {what};" in err and "remove it" in err
        assert sorted(p.name for p in docs.iterdir()) == ["_generated"]
        assert [p.read_text() for p in elsewhere.iterdir()] == ["not the docs'"]
        (docs / "_generated").unlink()
        (docs / "_generated").write_text("a file")
    (docs / "_generated").unlink()
    assert main(["reproduction-docs", str(docs)]) == 0  # the control: a docs folder without it
    assert (docs / "_generated" / "reproduction_table.rst").is_file()


# -- other vehicles and failing studies --------------------------------------------------
def test_other_vehicle_table():
    """An oversteer car: a study that needs a steady state it lacks is skipped, not a crash.

    Fig. 1.19's second ramp (10 -> 30 m/s) crosses this car's critical speed
    (27.4 m/s). Since issue 20 a maneuver runs through v_c from its steady
    start (its QSS is nan where none exists), so the pair is computed; the
    laziness limit needs a stable steady state at every level and is skipped
    with that reason.
    """
    car = Vehicle.from_preset("oversteer-demo")
    assert 10.0 < float(critical_speeds(car.params)) < 30.0
    rows = {r.key: r for r in report.reproduction_table(car)}
    pairs = rows["fig_1_19_ramp_time"]
    assert pairs.verdict == "reproduces" and pairs.computed == 20 / A_X_MAX
    lazy = rows["beyond_laziness_r_linear_5"]
    assert lazy.verdict == "skipped" and lazy.computed is None
    assert lazy.skipped.startswith("laziness limit: ") and "no stable steady state" in lazy.skipped
    assert rows["characteristic_speed"].verdict == "not computable"  # K < 0: none
    assert all(math.isfinite(r.computed) for r in rows.values() if r.computed is not None)
    assert all("for the chapter's vehicle" in r.note for r in rows.values())


def test_a_failing_study_skips_the_rows_that_depend_on_it(monkeypatch, by_key):
    def boom(*inputs):
        raise LazyVehError("no maneuver 1 for this car")

    monkeypatch.setitem(studies.STUDIES, "maneuver_1",
                        dataclasses.replace(studies.STUDIES["maneuver_1"], func=boom))
    rows = {r.key: r for r in report.reproduction_table()}
    for key in ("m1_delta", "m1_v_y0", "a_y_max", "m1_ay_error_max", "m1_vy_shift"):
        assert rows[key].verdict == "skipped", key
        assert rows[key].skipped == "maneuver 1: no maneuver 1 for this car"
        assert rows[key].computed is None and "{" not in rows[key].note
    for key in ("m2_delta_1", "m2_vy_lag", "S_a_25", "road1_max_error"):
        assert rows[key] == by_key[key], key


def _stub_studies(fail=""):
    """Two cheap studies, ``good`` and ``bad`` (``bad`` raises ``fail`` if given)."""
    def good(vehicle):
        return {"mass": vehicle.mass, "samples": [1.0, 2.0]}

    def bad(vehicle, good):
        if fail:
            raise LazyVehError(fail)
        return {"twice": 2 * good["mass"]}

    return {"good": studies.Study("good", good, ("vehicle",), "the good study"),
            "bad": studies.Study("bad", bad, ("vehicle", "good"), "the bad study")}


def _stub_figure(file, needs, plot=None):
    import matplotlib.pyplot as plt

    def draw(*values):
        fig, ax = plt.subplots(figsize=(1, 1))
        ax.plot([0, 1])
        return fig

    return figures.Figure(file, f"stub {file}", None, needs, plot or draw)


def _stub_reproduce(monkeypatch, n_figures=3, fail="", figure_list=None):
    """``reproduce`` with two trivial studies and ``n_figures`` tiny figures (fast)."""
    monkeypatch.setattr(studies, "STUDIES", _stub_studies(fail))
    monkeypatch.setattr(table, "ROWS", ())
    monkeypatch.setattr(numbers, "SECTIONS", (
        numbers.Section(("good",), ("good",), lambda v: v),
        numbers.Section(("bad",), ("bad",), lambda v: v)))
    if figure_list is None:
        figure_list = tuple(_stub_figure(f"stub_{i}.png", ("good",)) for i in range(n_figures))
    monkeypatch.setattr(figures, "FIGURES", tuple(figure_list))
    return 2 + len(figure_list) + 1


def test_a_failing_study_skips_its_figures_with_the_reason(tmp_path, monkeypatch):
    _stub_reproduce(monkeypatch, fail="no steady state at 99 m/s", figure_list=(
        _stub_figure("needs_bad.png", ("bad",)), _stub_figure("needs_good.png", ("good",))))
    result = report.reproduce(out=tmp_path, progress=False)
    reason = "the bad study: no steady state at 99 m/s"
    assert [(f.file, f.skipped) for f in result.figures] == [("needs_bad.png", reason),
                                                             ("needs_good.png", "")]
    assert (tmp_path / "needs_bad.png").read_bytes()[:4] == b"\x89PNG"  # a placeholder
    data = json.loads((tmp_path / "numbers.json").read_text())
    assert data["bad"] is None and data["good"]["mass"] == 1000.0
    assert data["log"] == [reason]
    md = (tmp_path / "report.md").read_text()
    assert f"*Not available for this vehicle: {reason}*" in md
    assert "Traceback" not in md


def test_numbers_json_is_the_same_with_and_without_figures(tmp_path, monkeypatch):
    """numbers.json is made from the studies before any figure draws, even one that mutates."""
    def meddle(good):
        good["samples"].append(99.0)
        good["mass"] = -1.0
        return _stub_figure("x", ()).plot()

    _stub_reproduce(monkeypatch, figure_list=(_stub_figure("meddle.png", ("good",), meddle),
                                              _stub_figure("plain.png", ("vehicle", "good"))))
    report.reproduce(out=tmp_path / "with", progress=False)
    _stub_reproduce(monkeypatch, figure_list=())
    report.reproduce(out=tmp_path / "without", progress=False)
    with_ = (tmp_path / "with" / "numbers.json").read_bytes()
    assert with_ == (tmp_path / "without" / "numbers.json").read_bytes()
    assert json.loads(with_)["good"] == {"mass": 1000.0, "samples": [1.0, 2.0]}


# -- the CLI -----------------------------------------------------------------------------------
def test_cli_reproduce(monkeypatch, capsys, quick_run):
    """The CLI passes its flags to ``reproduce`` and prints its result (the module's run)."""
    calls = []

    def fake(car, out, quick, **options):  # options: compare_chapter, once the CLI has it
        calls.append((car, out, quick))
        return quick_run

    monkeypatch.setattr(report, "reproduce", fake)
    assert main(["reproduce", "--quick", "--out", "somewhere", "--format", "json"]) == 0
    assert calls == [(Vehicle.from_preset("chapter"), "somewhere", True)]
    summary = json.loads(capsys.readouterr().out)
    assert summary == json.loads(json.dumps(quick_run.summary))
    assert set(report.CHAPTER_FIGURES.values()) <= set(summary["figures"])
    assert summary["wall_time"] > 0
    assert {"quantity", "chapter", "computed", "relative_difference", "note",
            "skipped"} <= set(summary["table"][0])
    assert main(["reproduce", "--preset", "oversteer-demo"]) == 0
    assert calls[-1] == (Vehicle.from_preset("oversteer-demo"), "lazyveh-report", False)
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith(f"wrote {len(quick_run.figures)} figures, numbers.json, report.md "
                               f"and index.html to "
                               f"{quick_run.out} in ")
    assert lines[1] == "  reproduces: 45, misprint: 4, computed only: 34, does not reproduce: 7"
    rows = [line for line in lines[3:] if not line.startswith("  ")]  # long names wrap
    assert len(rows) == len(quick_run.rows)
    assert rows[0].split()[-1] == "reproduces" and "S_a1 at v_x = 25 m/s" in rows[0]


def test_cli_reproduce_bad_vehicle(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[vehicle]\nmass = -1.0\n")
    assert main(["reproduce", "--vehicle", str(bad), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert str(bad) in err
    assert not (tmp_path / "x").exists()


# -- progress ------------------------------------------------------------------------------
_LINE = re.compile(r"reproduce: \[(\d+)/(\d+)\] (.+) \((\d+\.\d) s, (\d+\.\d) s total\)")


def test_progress_lines_when_stderr_is_not_a_terminal(_quick):
    """One flushed plain line per stage, in order, counting 1..n; no tqdm output."""
    result, err, _ = _quick
    assert "\r" not in err and "%|" not in err
    lines = err.splitlines()
    names = [*studies.STUDIES, *[f.file for f in result.figures], "report files"]
    assert len(lines) == len(names)
    n = len(names)
    seen, totals = [], []
    for i, line in enumerate(lines, start=1):
        m = _LINE.fullmatch(line)
        assert m, line
        assert (int(m[1]), int(m[2])) == (i, n)
        seen.append(m[3])
        assert float(m[4]) <= float(m[5])
        totals.append(float(m[5]))
    assert seen == names
    assert totals == sorted(totals)
    assert totals[-1] <= result.wall_time + 1.0


def test_progress_false_prints_nothing(tmp_path, capsys, monkeypatch):
    _stub_reproduce(monkeypatch)
    report.reproduce(out=tmp_path, progress=False)
    assert capsys.readouterr() == ("", "")
    assert (tmp_path / "index.html").exists()


def test_progress_default_lines_on_stubs(tmp_path, capsys, monkeypatch):
    n = _stub_reproduce(monkeypatch)
    report.reproduce(out=tmp_path)
    cap = capsys.readouterr()
    assert cap.out == ""
    lines = cap.err.splitlines()
    assert [_LINE.fullmatch(x).groups()[:3] for x in lines] == [
        (str(i), str(n), name) for i, name in
        enumerate(["good", "bad", "stub_0.png", "stub_1.png", "stub_2.png", "report files"],
                  1)]


class _Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize("on_terminal, progress", [(True, None), (False, True)])
def test_progress_bar_knows_its_total_from_the_start(tmp_path, monkeypatch, on_terminal,
                                                     progress):
    """A terminal (or ``progress=True``) gets the tqdm bar, total counted up front."""
    n = _stub_reproduce(monkeypatch)
    err = _Terminal() if on_terminal else io.StringIO()
    with contextlib.redirect_stderr(err):
        report.reproduce(out=tmp_path, progress=progress)
    text = err.getvalue()
    assert "reproduce: [" not in text
    frames = [f for f in text.split("\r") if f.strip()]
    assert f"0/{n}" in frames[0]
    assert f"{n}/{n}" in frames[-1]
    assert "100%" in frames[-1]
