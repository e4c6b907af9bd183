"""Renderers: the table and the report as Markdown, HTML, reST and JSON.

They take finished rows, figure records and numbers, and only format them;
nothing here computes. :func:`write_docs` writes the docs' reproduction page
and table fragment into a docs folder given by the caller.
"""

from __future__ import annotations

import base64
import html
import json
import os
from pathlib import Path

from .printed import about_tolerance
from .table import VERDICTS, TableRow

__all__ = ["DOCS_COMMAND", "HEADER", "render_html", "render_json", "render_markdown",
           "render_markdown_page", "render_rst_table", "write_docs"]

#: Column headers of the table.
HEADER = ["quantity", "chapter value", "computed", "relative difference", "note"]
_TABLE_START = "<!-- reproduction-table:start -->"
_TABLE_END = "<!-- reproduction-table:end -->"
#: The command that regenerates the docs' reproduction notes.
DOCS_COMMAND = "lazyveh-ctrl reproduction-docs docs"


def _md_table(rows: list[TableRow]) -> str:
    def cell(x):
        return x.replace("|", "\\|")

    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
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


def _verdict_lists(rows: list[TableRow]) -> str:
    groups: dict[str, list[str]] = {}
    for r in rows:
        groups.setdefault(r.verdict, []).append(r.quantity)
    parts = [f"- **{v}** ({len(groups[v])}): " + "; ".join(groups[v]) + "."
             for v in VERDICTS if v in groups]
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
    """
    docs = Path(docs)
    (docs / "_generated").mkdir(parents=True, exist_ok=True)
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


def _title(vehicle) -> str:
    return f"lazyveh-ctrl reproduction report: {_printable(vehicle.name or 'vehicle')}"


def _mode(quick: bool) -> str:
    return "quick (coarse grids, few Monte Carlo samples)" if quick else "full"


def render_markdown(vehicle, rows: list[TableRow], figures: list, log: list[str], quick: bool,
                    wall_time: float) -> str:
    """``report.md``: the table, the verdicts, the figures with captions and the log.

    Parameters
    ----------
    vehicle : Vehicle
        The car of the run.
    rows : list of TableRow
    figures : list of FigureRecord
    log : list of str
        Failures and warnings of the studies and the figures.
    quick : bool
    wall_time : float
        Seconds the run took.

    Returns
    -------
    str
    """
    md = [f"# {_title(vehicle)}", "",
          f"Mode: {_mode(quick)}. Wall time {wall_time:.1f} s. Every number is in "
          "`numbers.json` (SI).", "", "## The chapter's numbers", "", _md_table(rows),
          "## Verdicts", "", _verdict_lists(rows), "## Figures", ""]
    for f in figures:
        head = f"Fig. {f.chapter}" if f.chapter else "Beyond the chapter"
        skip = f" *Not available for this vehicle: {f.skipped}*" if f.skipped else ""
        md += [f"### {head}: {f.file}", "", f"![{f.file}]({f.file})", "",
               f"{f.caption}{skip}", ""]
    if log:
        md += ["## Log", ""] + [f"- {line}" for line in log] + [""]
    return "\n".join(md)


def render_html(vehicle, rows: list[TableRow], figures: list, log: list[str], quick: bool,
                wall_time: float, out: Path | str) -> str:
    """``index.html``: as :func:`render_markdown`, self-contained (figures embedded).

    Parameters
    ----------
    vehicle, rows, figures, log, quick, wall_time
        As for :func:`render_markdown`.
    out : path
        The folder holding the figure files, which are embedded.

    Returns
    -------
    str
    """
    esc, out = html.escape, Path(out)
    title = _title(vehicle)
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>{esc(title)}</title><style>"
             "body{font-family:sans-serif;max-width:70em;margin:auto;padding:1em}"
             "table{border-collapse:collapse;font-size:0.85em}"
             "td,th{border:1px solid #bbb;padding:3px 6px;vertical-align:top}"
             "figure{margin:2em 0}img{max-width:100%}"
             ".bad{background:#fde8e8}.ok{background:#eaf7ea}.mis{background:#fff4d6}"
             "</style></head><body>",
             f"<h1>{esc(title)}</h1><p>Mode: {esc(_mode(quick))}. Wall time {wall_time:.1f} s. "
             "Every number is in <a href='numbers.json'>numbers.json</a> (SI).</p>",
             "<h2>The chapter's numbers</h2><table><tr>"
             + "".join(f"<th>{esc(h)}</th>" for h in HEADER) + "</tr>"]
    css = {"reproduces": "ok", "does not reproduce": "bad", "misprint": "mis"}
    for r in rows:
        parts.append(f"<tr class='{css.get(r.verdict, '')}'>"
                     + "".join(f"<td>{esc(c)}</td>" for c in r.cells()) + "</tr>")
    parts.append("</table><h2>Figures</h2>")
    for f in figures:
        data = base64.b64encode((out / f.file).read_bytes()).decode("ascii")
        head = f"Fig. {f.chapter}" if f.chapter else "Beyond the chapter"
        skip = (f" <em>Not available for this vehicle: {esc(f.skipped)}</em>" if f.skipped
                else "")
        parts.append(f"<figure id='{esc(f.file)}'><img alt='{esc(f.file)}' "
                     f"src='data:image/png;base64,{data}'><figcaption><b>{esc(head)}</b> "
                     f"(<a href='{esc(f.file)}'>{esc(f.file)}</a>): {esc(f.caption)}{skip}"
                     "</figcaption></figure>")
    if log:
        parts.append("<h2>Log</h2><ul>" + "".join(f"<li>{esc(x)}</li>" for x in log)
                     + "</ul>")
    parts.append("</body></html>")
    return "\n".join(parts)


def render_json(numbers: dict) -> str:
    """``numbers.json``: the numbers as indented JSON (no NaN or inf).

    Parameters
    ----------
    numbers : dict
        JSON-ready, e.g. :func:`~lazyveh_ctrl.report.numbers.numbers`.

    Returns
    -------
    str
    """
    return json.dumps(numbers, indent=1, allow_nan=False)
