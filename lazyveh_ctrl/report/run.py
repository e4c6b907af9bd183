"""``reproduce``: run the studies, draw the figures, write the report files.

A run evaluates every study of :data:`~lazyveh_ctrl.report.studies.STUDIES`
once (one progress stage each), makes the table and ``numbers.json`` from
them, then draws each figure of :data:`~lazyveh_ctrl.report.figures.FIGURES`
from the studies it names (one stage each), and writes ``numbers.json``,
``report.md`` and ``index.html`` (stage ``report files``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import sys
import time
import warnings
from pathlib import Path

from ..errors import LazyVehError
from ..vehicle import Vehicle
from . import figures as _figures
from . import studies as _studies
from .numbers import numbers as _numbers
from .render import render_html, render_json, render_markdown
from .table import TableRow, table

__all__ = ["FigureRecord", "ReproductionResult", "reproduce"]

_DPI = 90


@dataclasses.dataclass(frozen=True)
class FigureRecord:
    """A figure written by :func:`reproduce`.

    Attributes
    ----------
    file : str
        File name inside the output folder.
    caption : str
        What it shows.
    chapter : str or None
        Chapter figure number (``'1.5'`` ...), None for beyond-chapter figures.
    skipped : str
        Empty, or why the study could not run for this vehicle (the file then
        holds that message).
    """

    file: str
    caption: str
    chapter: str | None
    skipped: str = ""

    def to_dict(self) -> dict:
        """JSON-ready record."""
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class ReproductionResult:
    """Outcome of :func:`reproduce`.

    Attributes
    ----------
    out : pathlib.Path
        Output folder.
    vehicle : Vehicle
    quick : bool
    figures : list of FigureRecord
    rows : list of TableRow
    numbers : dict
        Everything in ``numbers.json``.
    wall_time : float
        Seconds spent in :func:`reproduce`.
    """

    out: Path
    vehicle: Vehicle
    quick: bool
    figures: list[FigureRecord]
    rows: list[TableRow]
    numbers: dict
    wall_time: float

    def summary(self) -> dict:
        """JSON-ready summary: output folder, figures, table rows, wall time."""
        return {"out": str(self.out), "vehicle": self.vehicle.name, "quick": self.quick,
                "figures": [f.file for f in self.figures],
                "skipped": {f.file: f.skipped for f in self.figures if f.skipped},
                "table": [r.to_dict() for r in self.rows],
                "wall_time": self.wall_time}


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, OSError, ValueError):  # no isatty, or a closed stream
        return False


class _Progress:
    """Stage progress of :func:`reproduce` on ``stream``: a tqdm bar, lines or nothing.

    ``mode`` is ``"bar"``, ``"lines"`` or ``None`` (silent). The number of
    stages is known up front, so the bar moves from the first stage; in
    ``"lines"`` mode each finished stage prints one flushed line
    ``reproduce: [i/n] name (stage time, total elapsed)``.
    """

    def __init__(self, total: int, mode: str | None, stream):
        self.total, self.mode, self.stream = total, mode, stream
        self.done = 0
        self._start = time.perf_counter()
        self._bar = None
        if mode == "bar":
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc="reproduce", unit="stage", file=stream)

    @contextlib.contextmanager
    def stage(self, name: str):
        if self._bar is not None:
            self._bar.set_postfix_str(name)
        began = time.perf_counter()
        yield
        now = time.perf_counter()
        self.done += 1
        if self._bar is not None:
            self._bar.update(1)
        elif self.mode == "lines":
            print(f"reproduce: [{self.done}/{self.total}] {name} ({now - began:.1f} s, "
                  f"{now - self._start:.1f} s total)", file=self.stream, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _draw(fig: _figures.Figure, results: _studies.Results, log: list[str]):
    """Draw one figure: (matplotlib figure, skip reason)."""
    reason = results.failure([n for n in fig.needs if n not in _studies.BASE_INPUTS])
    if reason:
        return _figures.placeholder(reason), reason
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            drawn, skipped = fig.plot(*(results[n] for n in fig.needs)), ""
        except LazyVehError as exc:
            skipped = str(exc)
            log.append(f"{fig.file}: skipped: {exc}")
            drawn = _figures.placeholder(skipped)
    log.extend(f"{fig.file}: warning: {w.message}" for w in caught)
    return drawn, skipped


def reproduce(vehicle: Vehicle | None = None, out: str | Path = "lazyveh-report",
              quick: bool = False, progress: bool | None = None) -> ReproductionResult:
    """Run every study of the chapter and write figures, numbers and the report.

    Parameters
    ----------
    vehicle : Vehicle, optional
        The car; default the chapter's (``Vehicle.from_preset("chapter")``).
    out : path
        Output folder, created if missing; existing files of the same name
        are overwritten.
    quick : bool
        Coarse run: coarser map grids, smaller laziness maps, 16 Monte Carlo
        samples instead of 100. The table is the same.
    progress : bool or None, optional
        Progress on stderr, stage by stage: each study, each figure, then
        writing ``numbers.json``, ``report.md`` and ``index.html`` (stage
        ``report files``); the number of stages is known from the start.
        ``None`` (default) chooses: a tqdm bar when stderr is a terminal,
        otherwise (logs, CI) one plain line per finished stage, flushed at
        once, with the stage count, the stage's time and the total elapsed
        time, e.g.
        ``reproduce: [42/71] fig_1_07_r_maneuver_1.png (0.1 s, 4.3 s total)``.
        ``True`` forces the tqdm bar, ``False`` prints nothing.

    Returns
    -------
    ReproductionResult

    Raises
    ------
    OSError
        If the output folder cannot be written.

    Notes
    -----
    A study that cannot run for the vehicle (e.g. a speed above its critical
    speed) raises one of the library's bad-input errors; every table row and
    figure that needs it is then skipped: the figure is written as a
    placeholder naming the reason, the table cell is ``-`` with the reason in
    its note, and the reason is logged in ``numbers.json``. Any other
    exception is a real failure and propagates. ``numbers.json`` is made
    from the studies before any figure is drawn, so it does not depend on the
    figures. Figures use the Agg backend.
    """
    import matplotlib
    import matplotlib.pyplot as plt

    start = time.perf_counter()
    car = Vehicle.from_preset("chapter") if vehicle is None else vehicle
    if not isinstance(car, Vehicle):
        raise TypeError(f"vehicle must be a Vehicle or None, got {type(vehicle).__name__}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stream = sys.stderr
    if progress is None:
        mode = "bar" if _isatty(stream) else "lines"
    else:
        mode = "bar" if progress else None
    results = _studies.Results(car, quick)
    specs = _figures.FIGURES
    stages = _Progress(len(results.studies) + len(specs) + 1, mode, stream)
    previous = matplotlib.get_backend()
    plt.switch_backend("Agg")
    try:
        for name in results.studies:
            with stages.stage(name):
                results.evaluate(name)
        rows = table(results)
        numbers = _numbers(results, rows)
        numbers_text = render_json(numbers)
        figures, figure_log = [], []
        for spec in specs:
            with stages.stage(spec.file):
                fig, skipped = _draw(spec, results, figure_log)
                fig.savefig(out / spec.file, dpi=_DPI, bbox_inches="tight")
                plt.close(fig)
                figures.append(FigureRecord(spec.file, spec.caption_text(quick), spec.chapter,
                                            skipped))
        with stages.stage("report files"):
            wall = time.perf_counter() - start
            log = numbers["log"] + figure_log
            (out / "numbers.json").write_text(numbers_text, encoding="utf-8")
            (out / "report.md").write_text(
                render_markdown(car, rows, figures, log, quick, wall), encoding="utf-8")
            (out / "index.html").write_text(
                render_html(car, rows, figures, log, quick, wall, out), encoding="utf-8")
    finally:
        stages.close()
        plt.close("all")
        try:
            plt.switch_backend(previous)
        except Exception:  # noqa: BLE001 - an unusable previous backend is not our failure
            pass
    return ReproductionResult(out, car, quick, figures, rows, numbers, wall)
