"""Renderers: the table and the report as Markdown, HTML, reST and JSON.

They take finished rows, figure records and numbers, and only format them;
nothing here computes. :func:`write_docs` writes the docs' reproduction page
and table fragment into a docs folder given by the caller.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path

from .figures import PARTS, part_of
from .printed import about_tolerance
from .table import VERDICTS, StudyRow, TableRow

__all__ = ["DOCS_COMMAND", "HEADER", "render_html", "render_json", "render_markdown",
           "render_markdown_page", "render_rst_table", "write_docs"]

#: Column headers of the table.
HEADER = ["quantity", "chapter value", "computed", "relative difference", "note"]
_TABLE_START = "<!-- reproduction-table:start -->"
_TABLE_END = "<!-- reproduction-table:end -->"
#: The command that regenerates the docs' reproduction notes.
DOCS_COMMAND = "lazyveh-ctrl reproduction-docs docs"


def _is_study(rows) -> bool:
    """Whether ``rows`` are the study table of a car (not the reproduction table)."""
    return bool(rows) and isinstance(rows[0], StudyRow)


def _header(rows) -> list[str]:
    return rows[0].header() if _is_study(rows) else HEADER


def _md_table(rows: list[TableRow] | list[StudyRow]) -> str:
    def cell(x):
        return x.replace("|", "\\|")

    header = _header(rows)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in r.cells()) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def render_rst_table(rows: list[TableRow]) -> str:
    """The table as a reST ``list-table`` fragment (no section title).

    Parameters
    ----------
    rows : list of TableRow

    Returns
    -------
    str
    """
    def cell(x):
        return x.replace("*", r"\*").replace("`", r"\`").replace("|", r"\|")

    out = [".. list-table::", "   :header-rows: 1", "   :widths: 26 12 14 10 38", ""]
    for cells in [HEADER] + [r.cells() for r in rows]:
        out.append(f"   * - {cell(cells[0])}")
        out += [f"     - {cell(c)}" for c in cells[1:]]
    return "\n".join(out) + "\n"


def _verdict_groups(rows: list[TableRow]) -> list[tuple[str, list[str]]]:
    """``(verdict, quantities)`` for each verdict of :data:`VERDICTS` that rows have."""
    groups: dict[str, list[str]] = {}
    for r in rows:
        groups.setdefault(r.verdict, []).append(r.quantity)
    return [(v, groups[v]) for v in VERDICTS if v in groups]


def _verdict_lists(rows: list[TableRow]) -> str:
    parts = [f"- **{v}** ({len(names)}): " + "; ".join(names) + "."
             for v, names in _verdict_groups(rows)]
    return "\n".join(parts) + "\n"


_PAGE_INTRO = """\
# Reproduction notes

This page is generated; do not edit it by hand. Regenerate it (and
`docs/_generated/reproduction_table.rst`) with

    {command}

`tests/test_report.py` recomputes the table and fails if this page is out of
date. The same table, with the figures, is in `report.md` and `index.html`
written by `lazyveh-ctrl reproduce`. The printed values, with their digits
and how each is compared, are in `lazyveh_ctrl/presets/chapter_printed.toml`.

The computed column is what the library gives for the chapter's vehicle
(m = 1000 kg, a1 = 1 m, a2 = 1.5 m, I_z = 1650 kg m^2, C_a1 = C_a2 =
60 000 N/rad). Nothing is tuned to hit a printed number. The verdict that
opens each note is decided as follows:

- **reproduces**: equal to the printed digits (half a unit of the last
  printed digit), or, for the chapter's "about x" claims, within {about:g} % of x,
  or, for bounds, within the bound, or, for signs, of the printed sign;
- **does not reproduce**: otherwise; the note says under which conventions
  the number was computed;
- **misprint**: the printed number does not follow from the chapter's own
  equations (the project's ERRATA); the library keeps the computed value;
- **computed only**: the chapter prints no number for it.

Conventions. Maneuvers start in the steady state of their first inputs at
the origin with heading 0 (eqs. 1.72-1.73, 1.76-1.77) and are simulated
with the exact-discretisation engine on a 0.01 s grid holding every
breakpoint; QSS is S(v_x(t)) delta(t). Roads are built from the exact
construction values. Road following runs at constant speed with the
reference point at s = v_x t; the car starts on the road in the steady state
of the initial curvature with its velocity tangent to the road; the
cross-track error is the distance of the mass centre from the nearest road
point (searched around s = v_x t), left positive.
"""


def render_markdown_page(rows: list[TableRow]) -> str:
    """The whole ``docs/reproduction.md`` page for a table.

    Parameters
    ----------
    rows : list of TableRow

    Returns
    -------
    str
    """
    intro = _PAGE_INTRO.format(command=DOCS_COMMAND, about=100 * about_tolerance())
    return (intro + "\n## Verdicts\n\n" + _verdict_lists(rows) + "\n## The table\n\n"
            + _TABLE_START + "\n" + _md_table(rows) + _TABLE_END + "\n")


def write_docs(rows: list[TableRow], docs: Path | str) -> list[Path]:
    """Write ``reproduction.md`` and ``_generated/reproduction_table.rst`` into a docs folder.

    Parameters
    ----------
    rows : list of TableRow
        The table, e.g. :func:`~lazyveh_ctrl.report.reproduction_table` of
        the chapter's vehicle.
    docs : path
        The docs folder (``docs/`` of the repository).

    Returns
    -------
    list of pathlib.Path
        The files written.

    Raises
    ------
    ReportOutputError
        If ``docs/_generated`` is a symlink or not a folder (nothing is
        written): as :func:`~lazyveh_ctrl.report.reproduce` does with a
        report file in ``--out``, nothing is written through a link into
        another folder. A symlinked ``reproduction.md`` is replaced.
    """
    from .run import ReportOutputError

    docs = Path(docs)
    generated = docs / "_generated"
    if generated.is_symlink() or (os.path.lexists(generated) and not generated.is_dir()):
        what = "a symlink" if generated.is_symlink() else "not a folder"
        raise ReportOutputError(f"{str(generated)!r} is {what}; the table is written into a "
                                "folder _generated of the docs folder only: remove it")
    generated.mkdir(parents=True, exist_ok=True)
    md, rst = docs / "reproduction.md", docs / "_generated" / "reproduction_table.rst"
    _write_text(md, render_markdown_page(rows))
    _write_text(rst, render_rst_table(rows))
    return [md, rst]


def _write_text(path: Path, text: str) -> None:
    """Write ``path`` whole or not at all: a temporary file beside it, then a rename."""
    part = path.with_name(f".{path.name}.{os.getpid()}.part")
    try:
        with open(part, "x", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(part, path)
    finally:
        if part.exists():
            part.unlink()


def _printable(text: str) -> str:
    """``text``, or its ``repr`` if it holds control characters (a bidi override, a newline)."""
    return text if text.isprintable() else repr(text)


def _title(vehicle, study: bool = False) -> str:
    name = _printable(vehicle.name or "vehicle")
    return (f"lazyveh-ctrl study of a car: {name}" if study
            else f"lazyveh-ctrl reproduction report: {name}")


_STUDY_INTRO = ("A study of this car, not a reproduction: the chapter's maneuvers and roads "
                "at the speeds its own numbers call for. No number is judged against the "
                "chapter's, which are for the chapter's vehicle.")


def _mode(quick: bool) -> str:
    return "quick (coarse grids, few Monte Carlo samples)" if quick else "full"


def _figure_title(f) -> str:
    """``'Fig. 1.5'``, or the name of a figure beyond the chapter (``'pole locus'``)."""
    if f.chapter:
        return f"Fig. {f.chapter}"
    stem = f.file.rsplit(".", 1)[0]
    return stem.removeprefix("extra_").replace("_", " ")


def _figure_entry(f) -> str:
    """The contents entry of a figure: ``'Fig. 1.5 inputs maneuver 1'`` (from its file name)."""
    if not f.chapter:
        return _figure_title(f)
    words = f.file.rsplit(".", 1)[0].split("_")
    # fig_1_05_inputs_maneuver_1: the words after the figure number
    return " ".join([_figure_title(f), *words[3:]]) if words[:1] == ["fig"] else \
        _figure_title(f)


def _figure_id(f) -> str:
    """The HTML anchor of a figure: ``'fig-1-05-inputs-maneuver-1'`` from its file name."""
    stem = f.file.rsplit(".", 1)[0]
    return "fig-" + "".join(c if c.isalnum() else "-" for c in stem.removeprefix("fig_"))


def _by_part(figures: list) -> list[tuple[str, str, list]]:
    """``(anchor, title, figures)`` of each part of the report that has figures, in order."""
    known = {anchor for anchor, _ in PARTS}
    groups: dict[str, list] = {}
    for f in figures:
        part = getattr(f, "part", "") or part_of(f)
        groups.setdefault(part if part in known else "beyond", []).append(f)
    return [(anchor, title, groups[anchor]) for anchor, title in PARTS if anchor in groups]


def _sections(rows, notes, sheet=()) -> list[tuple[str, str]]:
    """``(anchor, title)`` of the sections before and after the figures' parts."""
    study = _is_study(rows)
    head = [("numbers", "The car's numbers" if study else "The chapter's numbers")]
    if study and notes:
        head.append(("speeds", "Speeds of this study"))
    if sheet:
        head.append(("standard", "Standard tests"))
    if not study:
        head.append(("verdicts", "Verdicts"))
    return head


#: What the "Standard tests" section says first.
_SHEET_INTRO = ("The car's test sheet (lazyveh_ctrl.proving_ground, `lazyveh-ctrl test all`): "
                "each standard test at its own defaults (80 km/h, 4 m/s^2, the 100 m circle) "
                "on the car's tire law, in SI units; a criterion is the standard's limit.")
_SHEET_RESULT = {None: "measured (the standard sets no limit)", True: "passed",
                 False: "failed"}


def _sheet_parts(res) -> dict:
    """One test of the sheet as text: title, conditions, metric cells, criteria, notes, result."""
    def num(x):
        return "-" if not math.isfinite(x) else f"{x:.4g}"

    cond = ", ".join(f"{k} = {v if isinstance(v, str) else num(v)}"
                     for k, v in res.conditions.items())
    criteria = [f"{v.clause}: {v.quantity} {num(v.value)} {'<=' if v.kind == 'max' else '>='} "
                f"{num(v.limit)}{'' if v.unit == '1' else ' ' + v.unit}: "
                f"{'pass' if v.passed else 'fail'}" + (f" (worst run {v.where})" if v.where
                                                        else "")
                for v in res.verdicts]
    result = (_SHEET_RESULT[res.passed] if res.completed else
              f"failed, not completed: {res.reason}")
    return {"title": f"{res.test}: {res.standard}", "conditions": f"Conditions: {cond}.",
            "cells": [(m.name, num(m.value), m.unit, m.description)
                      for m in res.metrics.values()],
            "criteria": criteria, "notes": list(res.notes), "result": f"Result: {result}."}


def _sheet_markdown(sheet) -> list[str]:
    md = ["## Standard tests", "", _SHEET_INTRO, ""]
    for res in sheet:
        p = _sheet_parts(res)
        md += [f"### {p['title']}", "", p["conditions"], ""]
        if p["cells"]:
            md += ["| metric | value | unit | meaning |", "|---|---|---|---|"]
            md += [f"| {' | '.join(c.replace('|', '/') for c in cell)} |"
                   for cell in p["cells"]] + [""]
        if p["criteria"] or p["notes"]:
            md += [f"- {line}" for line in p["criteria"] + p["notes"]] + [""]
        md += [p["result"], ""]
    return md


def _sheet_html(sheet) -> list[str]:
    esc = html.escape
    out = [f"<p>{esc(_SHEET_INTRO)}</p>"]
    for res in sheet:
        p = _sheet_parts(res)
        out.append(f"<h3>{esc(p['title'])}</h3><p>{esc(p['conditions'])}</p>")
        if p["cells"]:
            out.append("<div class='scroll'><table><thead><tr><th>metric</th><th>value</th>"
                       "<th>unit</th><th>meaning</th></tr></thead><tbody>"
                       + "".join("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in cell)
                                 + "</tr>" for cell in p["cells"]) + "</tbody></table></div>")
        if p["criteria"] or p["notes"]:
            out.append("<ul>" + "".join(f"<li>{esc(x)}</li>"
                                        for x in p["criteria"] + p["notes"]) + "</ul>")
        out.append(f"<p><b>{esc(p['result'])}</b></p>")
    return out


def render_markdown(vehicle, rows: list[TableRow] | list[StudyRow], figures: list,
                    log: list[str], quick: bool, wall_time: float, *,
                    notes: Sequence[str] = (), sheet: Sequence = ()) -> str:
    """``report.md``: the table, the verdicts, the figures by part with captions, the log.

    Parameters
    ----------
    vehicle : Vehicle
        The car of the run.
    rows : list of TableRow or of StudyRow
        The reproduction table, or the study table of another car (then the
        page has no verdicts).
    figures : list of FigureRecord
    log : list of str
        Failures and warnings of the studies and the figures.
    quick : bool
    wall_time : float
        Seconds the run took.
    notes : sequence of str, optional
        Why the run uses its speeds (``Speeds.notes``), for a study of a car.
    sheet : sequence of ProvingGroundResult, optional
        The car's standard tests (:mod:`lazyveh_ctrl.proving_ground`), a
        "Standard tests" section after the numbers (none if empty).

    Returns
    -------
    str
    """
    study = _is_study(rows)
    md = [f"# {_title(vehicle, study)}", "",
          f"Mode: {_mode(quick)}. Wall time {wall_time:.1f} s. Every number is in "
          "`numbers.json` (SI).", ""]
    if study:
        md += [_STUDY_INTRO, ""] + ([notes[0], ""] if notes else [])
    md += [f"## {'The car' if study else 'The chapter'}'s numbers", "", _md_table(rows)]
    if study and notes:
        md += ["## Speeds of this study", ""] + [f"- {n}" for n in notes] + [""]
    if sheet:
        md += _sheet_markdown(sheet)
    if not study:
        md += ["## Verdicts", "", _verdict_lists(rows)]
    for _, title, group in _by_part(figures):
        md += [f"## {title}", ""]
        for f in group:
            head = f"Fig. {f.chapter}" if f.chapter else "Beyond the chapter"
            skip = f" *Not available for this vehicle: {f.skipped}*" if f.skipped else ""
            md += [f"### {head}: {f.file}", "", f"![{f.file}]({f.file})", "",
                   f"{f.caption}{skip}", ""]
    if log:
        md += ["## Log", ""] + [f"- {line}" for line in log] + [""]
    return "\n".join(md)


# A figure wider than this over its height takes a whole row of the page.
_WIDE = 2.0


def _png_size(data: bytes) -> tuple[int, int]:
    """Width and height [px] of a PNG from its header; (0, 0) if it is not one."""
    if data[:8] != b"\x89PNG\r\n\x1a\n" or len(data) < 24:
        return 0, 0
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


_CSS = (
    "body{margin:0;font-family:system-ui,sans-serif;line-height:1.4;color:#222;"
    "display:grid;grid-template-columns:17em minmax(0,1fr)}"
    "nav{position:sticky;top:0;height:100vh;overflow-y:auto;box-sizing:border-box;"
    "padding:1em;background:#f4f5f7;border-right:1px solid #ddd;font-size:0.9em}"
    "nav h2{font-size:1.1em;margin:0 0 0.5em}nav ol{padding-left:1.2em;margin:0}"
    "nav ol ol{font-size:0.9em;color:#555}nav a{text-decoration:none}"
    "nav a:hover{text-decoration:underline}"
    "main{padding:1em 2em 4em;max-width:120em;box-sizing:border-box}"
    "section{scroll-margin-top:0.5em}h2{border-bottom:1px solid #ccc;padding-bottom:0.2em}"
    "h2 a.top{font-size:0.6em;font-weight:normal;float:right}"
    ".scroll{overflow-x:auto}"
    "table{border-collapse:collapse;font-size:0.85em}"
    "td,th{border:1px solid #bbb;padding:3px 6px;vertical-align:top;text-align:left}"
    "th{background:#eef0f3;position:sticky;top:0}"
    ".figures{display:grid;grid-template-columns:repeat(auto-fill,minmax(28em,1fr));"
    "gap:1.5em 2em;align-items:start}"
    "figure{margin:0;scroll-margin-top:0.5em}figure.wide{grid-column:1/-1}"
    "figure img{display:block;max-width:100%;height:auto;margin:0 auto;"
    "border:1px solid #ddd;background:#fff}figure a:hover img{border-color:#36c}"
    "figcaption{font-size:0.9em;margin-top:0.4em}"
    ".bad{background:#fde8e8}.ok{background:#eaf7ea}.mis{background:#fff4d6}"
    "@media (max-width:60em){body{display:block}"
    "nav{position:static;height:auto;border-right:0;border-bottom:1px solid #ddd}"
    ".figures{grid-template-columns:1fr}}"
)


def render_html(vehicle, rows: list[TableRow] | list[StudyRow], figures: list,
                log: list[str], quick: bool, wall_time: float, out: Path | str, *,
                notes: Sequence[str] = (), sheet: Sequence = ()) -> str:
    """``index.html``: as :func:`render_markdown`, self-contained (figures embedded).

    A contents list (kept in view at the side) links to each section: the
    table first, then the verdicts (or, for a study of a car, its speeds),
    then one section per part of the chapter (steady state, maneuvers, maps,
    ICR, roads) and the figures beyond it, and the log. Figures sit two to a
    row at readable width; each links to its full-size file (click to
    enlarge). Plain HTML and CSS: no script, nothing from the network.

    Parameters
    ----------
    vehicle, rows, figures, log, quick, wall_time, notes, sheet
        As for :func:`render_markdown`.
    out : path
        The folder holding the figure files, which are embedded.

    Returns
    -------
    str
    """
    esc, out = html.escape, Path(out)
    study = _is_study(rows)
    title = _title(vehicle, study)
    parts_ = _by_part(figures)
    head = _sections(rows, notes, sheet)
    tail = [("log", "Log")] if log else []

    def heading(text):
        return (f"<h2>{esc(text)} <a class='top' href='#contents' "
                "title='back to the contents'>contents</a></h2>")

    toc = ["<nav id='contents' aria-label='Contents'><h2>Contents</h2><ol>"]
    toc += [f"<li><a href='#{a}'>{esc(t)}</a></li>" for a, t in head]
    for anchor, text, group in parts_:
        toc.append(f"<li><a href='#{anchor}'>{esc(text)}</a><ol>"
                   + "".join(f"<li><a href='#{_figure_id(f)}'>{esc(_figure_entry(f))}</a>"
                             "</li>" for f in group) + "</ol></li>")
    toc += [f"<li><a href='#{a}'>{esc(t)}</a></li>" for a, t in tail]
    toc.append("</ol></nav>")

    body = [f"<main><header><h1>{esc(title)}</h1><p>Mode: {esc(_mode(quick))}. Wall time "
            f"{wall_time:.1f} s. Every number is in <a href='numbers.json'>numbers.json</a> "
            "(SI); click a figure to open it at full size.</p>"
            + (f"<p>{esc(_STUDY_INTRO)}</p>" if study else "")
            + (f"<p>{esc(notes[0])} <a href='#speeds'>Speeds of this study</a>.</p>"
               if study and notes else "") + "</header>"]
    css = {"reproduces": "ok", "does not reproduce": "bad", "misprint": "mis"}
    table = ["<div class='scroll'><table><thead><tr>"
             + "".join(f"<th>{esc(h)}</th>" for h in _header(rows)) + "</tr></thead><tbody>"]
    for r in rows:
        table.append(f"<tr class='{'' if study else css.get(r.verdict, '')}'>"
                     + "".join(f"<td>{esc(c)}</td>" for c in r.cells()) + "</tr>")
    table.append("</tbody></table></div>")
    for anchor, text in head:
        body.append(f"<section id='{anchor}'>{heading(text)}")
        if anchor == "numbers":
            body += table
        elif anchor == "speeds":
            body.append("<ul>" + "".join(f"<li>{esc(n)}</li>" for n in notes) + "</ul>")
        elif anchor == "standard":
            body += _sheet_html(sheet)
        else:
            body.append("<ul>" + "".join(
                f"<li><b>{esc(v)}</b> ({len(names)}): {esc('; '.join(names))}.</li>"
                for v, names in _verdict_groups(rows)) + "</ul>")
        body.append("</section>")
    for anchor, text, group in parts_:
        body.append(f"<section id='{anchor}'>{heading(text)}<div class='figures'>")
        for f in group:
            raw = (out / f.file).read_bytes()
            data = base64.b64encode(raw).decode("ascii")
            skip = (f" <em>Not available for this vehicle: {esc(f.skipped)}</em>"
                    if f.skipped else "")
            width, height = _png_size(raw)
            wide = " class='wide'" if width > _WIDE * height else ""
            body.append(
                f"<figure id='{_figure_id(f)}'{wide}><a href='{esc(f.file)}' title='full size'>"
                f"<img alt='{esc(_figure_title(f))}: {esc(f.caption)}' "
                f"src='data:image/png;base64,{data}'></a><figcaption><b>"
                f"{esc(_figure_title(f))}</b> (<a href='{esc(f.file)}'>{esc(f.file)}</a>): "
                f"{esc(f.caption)}{skip}</figcaption></figure>")
        body.append("</div></section>")
    if log:
        body.append(f"<section id='log'>{heading('Log')}<ul>"
                    + "".join(f"<li>{esc(x)}</li>" for x in log) + "</ul></section>")
    body.append("</main>")
    page = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{esc(title)}</title><style>{_CSS}</style></head><body>",
            *toc, *body, "</body></html>"]
    return "\n".join(page)


def render_json(numbers: dict) -> str:
    """``numbers.json``: the numbers as indented JSON (no NaN or inf, no -0.0).

    Parameters
    ----------
    numbers : dict
        JSON-ready, e.g. :func:`~lazyveh_ctrl.report.numbers.numbers`.

    Returns
    -------
    str
    """
    from ..core.conventions import no_negative_zero

    return json.dumps(no_negative_zero(numbers), indent=1, allow_nan=False)
