r"""``reproduce``: every study of the chapter, its figures and its numbers.

:func:`reproduce` runs the chapter's studies for a vehicle (the chapter's by
default) and writes into one folder

* a figure per chapter figure, Figs. 1.5-1.27, with the figure number in the
  file name (``fig_1_05_inputs_maneuver_1.png`` ...), and beyond-chapter
  figures (pole locus, Bode family, laziness maps, feed-forward laws,
  feedback under mismatch, Monte Carlo);
* ``numbers.json``: the table and every computed quantity, SI units, by name;
* ``report.md`` and a self-contained ``index.html`` (figures embedded) with
  captions and the table **quantity | chapter value | computed | relative
  difference | note** of every number the chapter prints.

That is the reproduction, for the chapter's car. For any other car the
report is a study of that car instead: the same studies and figures at the
speeds its own numbers call for (the Fig. 1.27 runs about its own tangent
speed, the maneuvers' steers from its own S_a, every run of an oversteer car
below 95 % of its critical speed, which the report says), and the table
**quantity | this car | note** of its handling, gains, lags, maneuvers and
road runs (:func:`car_table`), judged against nothing; with
``compare_chapter=True`` a column **chapter car** gives the chapter car's
value of each row beside it. Its report adds a section **Standard tests**:
the car's test sheet (:mod:`lazyveh_ctrl.proving_ground`, every test at the
standards' defaults, with the criteria where a standard has them).

The report is data over a few small parts:

* :mod:`~lazyveh_ctrl.report.printed`: the chapter's printed values, read
  from ``lazyveh_ctrl/presets/chapter_printed.toml``, and how a computed value
  is compared with them;
* :mod:`~lazyveh_ctrl.report.studies`: the studies, pure functions of the
  car, ``quick`` and each other, memoised per run; one that fails skips
  whatever depends on it;
* :mod:`~lazyveh_ctrl.report.table`: the rows, each naming its study and how
  to read its value;
* :mod:`~lazyveh_ctrl.report.numbers`: the parts of ``numbers.json``;
* :mod:`~lazyveh_ctrl.report.figures`: the figures, each naming its studies
  and a plotting function;
* :mod:`~lazyveh_ctrl.report.render`: Markdown, HTML, reST and JSON;
* :mod:`~lazyveh_ctrl.report.run`: :func:`reproduce` itself.

The table does not depend on ``quick``: it comes from the closed-form
steady state, the chapter maneuvers on their default 0.01 s grid and the
road runs on their default grid, so :func:`reproduction_table` (no figures)
gives the same rows as a full run. ``docs/reproduction.md`` and
``docs/_generated/reproduction_table.rst`` are generated from it::

    lazyveh-ctrl reproduction-docs docs

Nothing is tuned to match a printed number: the computed column is what the
library gives, and the note says why it differs (the misprints listed in the
project's ERRATA, claims the model does not reproduce, the conventions used).
"""

from __future__ import annotations

from .figures import CHAPTER_FIGURES
from .printed import chapter_printed
from .render import render_markdown_page, render_rst_table, write_docs
from .run import FigureRecord, ReproductionResult, reproduce
from .table import StudyRow, TableRow, car_table, reproduction_table

__all__ = [
    "CHAPTER_FIGURES",
    "FigureRecord",
    "ReproductionResult",
    "StudyRow",
    "TableRow",
    "car_table",
    "chapter_printed",
    "render_markdown_page",
    "render_rst_table",
    "reproduce",
    "reproduction_table",
    "write_docs",
]
