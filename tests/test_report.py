"""Tests for ``lazyveh_ctrl.report`` and ``lazyveh-ctrl reproduce``.

One quick reproduction runs per module (about 15 s); the CLI runs once more.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
from pathlib import Path

import pytest

from lazyveh_ctrl import Vehicle, report
from lazyveh_ctrl.cli import main

DOCS = Path(__file__).resolve().parents[1] / "docs"


@pytest.fixture(scope="module")
def _quick(tmp_path_factory):
    """The one quick reproduction, default ``progress`` with stderr not a terminal."""
    out = tmp_path_factory.mktemp("report")
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        result = report.reproduce(out=out, quick=True)
    return result, err.getvalue()


@pytest.fixture(scope="module")
def quick_run(_quick):
    return _quick[0]


@pytest.fixture(scope="module")
def rows():
    return report.reproduction_table()


def test_every_chapter_figure_is_written(quick_run):
    files = {f.file for f in quick_run.figures}
    assert set(report.CHAPTER_FIGURES.values()) <= files
    numbers = sorted(float(n.split(".")[1]) for n in report.CHAPTER_FIGURES)
    assert numbers == list(range(5, 28))
    for f in quick_run.figures:
        path = quick_run.out / f.file
        assert path.stat().st_size > 1000, f.file
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert not f.skipped, (f.file, f.skipped)
    extras = [f for f in quick_run.figures if f.chapter is None]
    for word in ("pole_locus", "bode", "laziness_map", "feedforward", "mismatch",
                 "monte_carlo"):
        assert any(word in f.file for f in extras), word


def test_numbers_json_holds_the_table(quick_run):
    data = json.loads((quick_run.out / "numbers.json").read_text())
    assert data["quick"] is True
    assert data["vehicle"]["mass"] == 1000.0
    keys = {r["key"] for r in data["table"]}
    for key in ("S_a_25", "S_a_20", "S_y_10", "S_r_10", "C_r_times_vx", "m1_delta",
                "m2_t_1", "road1_alpha0", "road2_X_O", "m1_ay_error_max", "m1_vy_shift",
                "road1_max_error", "road2_max_error", "tangent_speed", "road2_a_c"):
        assert key in keys, key
    assert len(data["table"]) == len(quick_run.rows)
    assert {f["file"] for f in data["figures"]} == {f.file for f in quick_run.figures}
    mc = data["monte_carlo"]
    assert mc["n"] == 16 and len(mc["static"]["samples"]) == 16
    assert data["studies"]["handling"]["tangent_speed"] == pytest.approx(15.0)


def test_report_pages_reference_every_figure(quick_run):
    md = (quick_run.out / "report.md").read_text()
    page = (quick_run.out / "index.html").read_text()
    for f in quick_run.figures:
        assert f"]({f.file})" in md
        assert f"href='{f.file}'" in page
    assert page.count("data:image/png;base64,") == len(quick_run.figures)
    for header in ("quantity", "chapter value", "computed", "relative difference", "note"):
        assert header in md and header in page


def test_table_values_come_from_the_library(rows):
    by_key = {r.key: r for r in rows}
    # printed to the digits of the chapter, eqs. (1.71)-(1.74)
    assert by_key["S_a_25"].computed == pytest.approx(136.36, abs=0.005)
    assert by_key["S_a_20"].computed == pytest.approx(104.35, abs=0.005)
    assert by_key["m1_delta_deg"].computed == pytest.approx(2.06, abs=0.005)
    # ERRATA: (1.56) sign; road 2 centre
    assert by_key["C_r_times_vx"].computed == pytest.approx(30000.0)
    assert by_key["C_r_times_vx"].verdict == "misprint"
    assert by_key["road2_X_O"].verdict == "misprint"
    assert by_key["road1_X_O1"].verdict == "reproduces"
    for r in rows:
        if r.relative_difference is not None:
            assert r.relative_difference == pytest.approx(
                (r.computed - r.chapter_value) / abs(r.chapter_value))
        assert r.verdict in ("reproduces", "does not reproduce", "misprint", "computed only")
        if r.verdict == "does not reproduce":
            assert r.note, r.key


def test_row_verdicts_follow_the_printed_digits():
    row = report.TableRow("x", "x", "0.036", 0.03649, "rad", "digits")
    assert row.reproduces
    assert not report.TableRow("x", "x", "0.036", 0.03651, "rad", "digits").reproduces
    assert report.TableRow("x", "x", "0.2", 0.19, "m", "bound").reproduces
    assert not report.TableRow("x", "x", "1", 1.3, "m", "about").reproduces
    assert report.TableRow("x", "x", "< 0", -0.1, "rad", "sign").reproduces
    assert report.TableRow("x", "x", "0", 0.0, "m/s", "digits").relative_difference is None


def test_doc_table_is_in_sync(rows):
    """docs/reproduction.md and the reST fragment are generated from the same rows.

    Regenerate them with ``python -m lazyveh_ctrl.report --write-docs``.
    """
    md = (DOCS / "reproduction.md").read_text(encoding="utf-8")
    assert md == report.render_markdown_page(rows), (
        "docs/reproduction.md is stale: run `python -m lazyveh_ctrl.report --write-docs`")
    rst = DOCS / "_generated" / "reproduction_table.rst"
    assert rst.read_text(encoding="utf-8") == report.render_rst_table(rows)
    assert not rst.read_text().lstrip().startswith(("=", "-"))  # no section title


def test_write_docs(tmp_path, rows):
    md, rst = report.write_docs(rows, tmp_path)
    assert md.read_text() == report.render_markdown_page(rows)
    assert rst.read_text().startswith(".. list-table::")


def test_other_vehicle_table(tmp_path):
    """An oversteer car: studies above its critical speed are not computable, not a crash."""
    car = Vehicle.from_preset("oversteer-demo")
    rows = report.reproduction_table(car)
    assert any(r.computed is None for r in rows)
    assert all(math.isfinite(r.computed) for r in rows if r.computed is not None)


def test_cli_reproduce_json(tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["reproduce", "--quick", "--out", str(out), "--format", "json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["out"] == str(out)
    assert set(report.CHAPTER_FIGURES.values()) <= set(summary["figures"])
    assert summary["wall_time"] > 0
    assert {"quantity", "chapter", "computed", "relative_difference", "note"} <= set(
        summary["table"][0])
    assert (out / "index.html").exists()


def test_cli_reproduce_bad_vehicle(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[vehicle]\nmass = -1.0\n")
    assert main(["reproduce", "--vehicle", str(bad), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert str(bad) in err
    assert not (tmp_path / "x").exists()


def test_monte_carlo_fallback_plants_are_seeded_and_in_spread(chapter_car):
    a = report._mc_plants(chapter_car, 8)
    b = report._mc_plants(chapter_car, 8)
    assert [p.params.tolist() for p in a] == [p.params.tolist() for p in b]
    for p in a:
        for field, w in report._MC_SPREAD.items():
            ratio = getattr(p, field) / getattr(chapter_car, field)
            assert 1 - w <= ratio <= 1 + w


_LINE = re.compile(r"reproduce: \[(\d+)/(\d+)\] (.+) \((\d+\.\d) s, (\d+\.\d) s total\)")


def test_progress_lines_when_stderr_is_not_a_terminal(_quick):
    """One flushed plain line per stage, in order, counting 1..n; no tqdm output."""
    result, err = _quick
    assert "\r" not in err and "%|" not in err
    lines = err.splitlines()
    names = ["studies", *[f.file for f in result.figures], "report files"]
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


def _stub_reproduce(monkeypatch, n_figures=3):
    """``reproduce`` with trivial studies and ``n_figures`` tiny figures (fast)."""
    import matplotlib.pyplot as plt

    def jobs(st, quick, numbers, log):
        def draw():
            assert st["studied"], "a figure drew before the studies ran"
            fig, ax = plt.subplots(figsize=(1, 1))
            ax.plot([0, 1])
            return fig
        return [(f"stub_{i}.png", "stub", None, draw) for i in range(n_figures)]

    monkeypatch.setattr(report, "_figure_jobs", jobs)
    monkeypatch.setattr(report, "_studies", lambda car, log: {"vehicle": car, "studied": True})
    monkeypatch.setattr(report, "_rows", lambda st: [])
    monkeypatch.setattr(report, "_study_numbers", lambda st: {})
    return n_figures + 2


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
        enumerate(["studies", "stub_0.png", "stub_1.png", "stub_2.png", "report files"], 1)]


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
