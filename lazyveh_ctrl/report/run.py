"""``reproduce``: run the studies, draw the figures, write the report files.

A run evaluates every study of :data:`~lazyveh_ctrl.report.studies.STUDIES`
once (one progress stage each), makes the table and ``numbers.json`` from
them, then draws each figure of :data:`~lazyveh_ctrl.report.figures.FIGURES`
from the studies it names (one stage each), and writes ``numbers.json``,
``report.md`` and ``index.html`` (stage ``report files``).

Writing is safe. The output folder is checked and locked before any study
runs; everything is written into a staging folder inside it, and the
finished files replace the previous report's only when all of them are
complete. A run that is interrupted or killed leaves the previous report as
it was.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import json
import os
import secrets
import shutil
import signal
import stat
import sys
import tempfile
import threading
import time
import warnings
from pathlib import Path

from ..core.reprs import short_repr
from ..errors import LazyVehError, check_option
from ..vehicle import Vehicle
from . import figures as _figures
from . import studies as _studies
from .numbers import numbers as _numbers
from .render import render_html, render_json, render_markdown
from .table import StudyRow, TableRow, study_table, table

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: byte-range locks instead of flock
    fcntl = None
    import msvcrt

__all__ = ["LOCK_NAME", "REPORT_FILES", "FigureRecord", "ReportOutputError",
           "ReproductionResult", "reproduce"]

_DPI = 90
# zlib level of a quick run's figures (the full run's is PIL's default, 6).
_QUICK_PNG = 1
#: The lock file a run holds in its output folder (it holds the run's pid).
LOCK_NAME = ".lazyveh-report.lock"
#: The report's own files besides its figures; only these and the figures of
#: :data:`~lazyveh_ctrl.report.figures.FIGURES` are ever replaced in the folder.
REPORT_FILES = ("numbers.json", "report.md", "index.html")
_STAGING_PREFIX = ".lazyveh-report-staging-"
_SWAP_NAME = ".lazyveh-report.swap"
# The mark of a staging folder a run made: a file holding the run's id.
_MARK_NAME = ".lazyveh-run"
# What a study or a figure may raise on a car for which its numerics break down
# (``math domain error``, ``LinAlgError``, overflow): the report marks it failed.
# LazyVehError is a ValueError too; anything else is a bug and propagates.
_NUMERICAL_ERRORS = (ArithmeticError, ValueError)


class ReportOutputError(LazyVehError):
    """The output folder of :func:`reproduce` cannot hold the report.

    It is a file or under one, cannot be created or written, holds a folder
    where a report file goes, or another run is writing into it.
    """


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
    part : str
        The part of the report it is shown in (an anchor of
        :data:`~lazyveh_ctrl.report.figures.PARTS`); ``""``: found from
        ``file`` and ``chapter`` (:func:`~lazyveh_ctrl.report.figures.part_of`).
    """

    file: str
    caption: str
    chapter: str | None
    skipped: str = ""
    part: str = ""

    def __post_init__(self):
        if not self.part:
            object.__setattr__(self, "part", _figures.part_of(self))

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
        The reproduction table (the chapter's car); empty for a study of
        another car.
    numbers : dict
        Everything in ``numbers.json``.
    wall_time : float
        Seconds spent in :func:`reproduce`.
    basis : str
        ``'chapter'`` (the reproduction: the chapter's car at the chapter's
        speeds) or ``'car'`` (a study of another car at its own speeds).
    car_rows : list of StudyRow
        The study table of the car (basis ``'car'``); empty for the chapter's.
    speeds : Speeds or None
        The speeds of the run, with the reasons in ``speeds.notes``.
    """

    out: Path
    vehicle: Vehicle
    quick: bool
    figures: list[FigureRecord]
    rows: list[TableRow]
    numbers: dict
    wall_time: float
    basis: str = "chapter"
    car_rows: list[StudyRow] = dataclasses.field(default_factory=list)
    speeds: _studies.Speeds | None = None

    @property
    def table(self) -> list[TableRow] | list[StudyRow]:
        """The table of the report: :attr:`rows` or, for another car, :attr:`car_rows`."""
        return self.rows if self.basis == "chapter" else self.car_rows

    @property
    def summary(self) -> dict:
        """JSON-ready summary: output folder, basis, figures, table rows, wall time."""
        return {"out": str(self.out), "vehicle": self.vehicle.name, "quick": self.quick,
                "basis": self.basis,
                "figures": [f.file for f in self.figures],
                "skipped": {f.file: f.skipped for f in self.figures if f.skipped},
                "table": [r.to_dict() for r in self.table],
                "wall_time": self.wall_time}

    def __repr__(self) -> str:
        return short_repr(self, "vehicle", "basis", "quick", "wall_time", out=str(self.out),
                          figures=len(self.figures), rows=len(self.table))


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


class _NumericalFailure(LazyVehError):
    """A study's numerics broke down for this car (raised in place of the original error)."""


def _reason(exc: BaseException) -> str:
    """The reason a study or figure failed, one line: the library's message, or the error."""
    if isinstance(exc, LazyVehError):
        return str(exc)
    return f"numerical failure for this vehicle ({type(exc).__name__}: {exc})"


def _guarded(study: _studies.Study) -> _studies.Study:
    """``study`` whose numerical failures are bad-input failures, so its dependents skip."""
    def func(*values):
        try:
            return study.func(*values)
        except LazyVehError:
            raise
        except _NUMERICAL_ERRORS as exc:
            raise _NumericalFailure(_reason(exc)) from exc

    return dataclasses.replace(study, func=func)


# -- the output folder -----------------------------------------------------------------
def _output_folder(out) -> tuple[Path, bool]:
    """Check ``out`` and create it if missing: (folder, whether this run created it)."""
    text = os.fspath(out)
    if not text.strip():
        raise ReportOutputError(f"output folder must be a folder name, got {text!r}")
    folder = Path(text)
    shown = repr(text)
    try:
        exists = folder.exists()
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte
        raise ReportOutputError(f"output folder {shown} is not a usable name: {exc}") from None
    if exists and not folder.is_dir():
        raise ReportOutputError(f"output folder {shown} is a file; give a folder (it is "
                                "created if missing)")
    if not exists and folder.is_symlink():
        raise ReportOutputError(f"output folder {shown} is a symlink to nowhere")
    created = not exists
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise ReportOutputError(f"output folder {shown} is under a file, not a folder") \
            from None
    except OSError as exc:
        raise ReportOutputError(f"output folder {shown} cannot be created: "
                                f"{exc.strerror or exc}") from None
    return folder, created


def _check_targets(folder: Path, names: list[str]) -> None:
    """Refuse a folder where a report file would replace a folder."""
    for name in names:
        target = folder / name
        if target.is_dir() and not target.is_symlink():
            raise ReportOutputError(f"output folder {str(folder)!r} holds a folder {name!r} "
                                    "where the report writes a file; move it away")


class _Lock:
    """The one-writer lock of an output folder: ``LOCK_NAME`` holding the writer's pid.

    The file is locked with ``flock`` (a byte-range lock on Windows), which the
    system releases when its process dies, so the lock of a killed run is taken
    over by the next one. The holder removes the file when it is done; a
    taker checks that the file it locked is still the one in the folder.
    """

    def __init__(self, folder: Path):
        self.folder, self.path = folder, folder / LOCK_NAME
        self._fd: int | None = None

    def _refuse(self, why: str) -> ReportOutputError:
        return ReportOutputError(f"output folder {str(self.folder)!r} {why}")

    def acquire(self) -> None:
        flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(
            os, "O_CLOEXEC", 0)
        for _ in range(20):
            try:
                fd = os.open(self.path, flags, 0o644)
            except OSError as exc:
                if exc.errno == errno.ELOOP:
                    raise self._refuse(f"cannot be written: its {LOCK_NAME} is a symlink; "
                                       "remove it") from None
                raise self._refuse(f"cannot be written: {exc.strerror or exc}") from None
            try:
                locked = _try_lock(fd)
            except OSError as exc:
                os.close(fd)
                raise self._refuse(f"cannot be locked: {exc.strerror or exc}") from None
            if not locked:
                pid = _read_pid(fd)
                os.close(fd)
                raise self._refuse(f"is being written by another run (pid {pid}); wait for "
                                   "it to finish or choose another --out")
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(self.path, follow_symlinks=False))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # its holder removed it between our open and our lock: again
        else:  # pragma: no cover - twenty lost races in a row
            raise self._refuse("is being written by another run; wait for it to finish")
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode("ascii"))
        self._fd = fd

    def release(self) -> None:
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        if fcntl is not None:  # unlink while locked, so no one locks a removed file
            with contextlib.suppress(OSError):
                os.unlink(self.path)
            os.close(fd)
        else:  # pragma: no cover - Windows cannot remove an open file
            os.close(fd)
            with contextlib.suppress(OSError):
                os.unlink(self.path)


def _try_lock(fd: int) -> bool:
    """Lock ``fd`` without waiting: False if another process holds it.

    Any other failure (a file system without locks) raises :class:`OSError`.
    """
    if fcntl is None:  # pragma: no cover - Windows: a failed byte-range lock is a holder
        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def _read_pid(fd: int) -> str:
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    except (OSError, AttributeError):  # no pread on Windows
        text = ""
    return text if text.isdigit() else "unknown"


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError, AttributeError):  # not every system syncs folders
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_bytes(path: Path, data: bytes) -> None:
    """Write a new file in the staging folder and flush it to disk."""
    with open(path, "xb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def _save_figure(fig, path: Path, compress_level: int = 6) -> None:
    """Write ``fig`` as a PNG at :data:`_DPI`, cropped to its tight box, drawn once.

    ``savefig(bbox_inches="tight")`` draws a figure twice (once to find the
    box, once into it), and the second draw, on a new renderer, measures
    every text again. Here the figure is drawn once, and the pixels of its
    tight box padded by ``rcParams['savefig.pad_inches']`` are written, the
    pad beyond the canvas in the figure's face colour: the picture of a
    tight save, whose final draw keeps the positions of the first. A figure drawing
    beyond its canvas is saved the usual way. ``compress_level`` is zlib's
    (PIL's default 6; a quick run writes 1: half the encoding time, files
    about 20 % larger).
    """
    import matplotlib as mpl
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    fig.set_dpi(_DPI)
    canvas.draw()
    renderer = canvas.get_renderer()
    box = fig.get_tightbbox(renderer)
    width, height = renderer.width, renderer.height
    with open(path, "xb") as fh:
        if (box.x0 * _DPI >= -0.5 and box.y0 * _DPI >= -0.5 and box.x1 * _DPI <= width + 0.5
                and box.y1 * _DPI <= height + 0.5):
            box = box.padded(mpl.rcParams["savefig.pad_inches"])
            x0, x1 = (round(v * _DPI) for v in (box.x0, box.x1))
            y0, y1 = (round(height - v * _DPI) for v in (box.y1, box.y0))  # rows from the top
            face = np.round(255 * np.array(mpl.colors.to_rgba(fig.get_facecolor())))
            pixels = np.empty((y1 - y0, x1 - x0, 4), dtype=np.uint8)
            pixels[...] = face.astype(np.uint8)
            rows, cols = slice(max(y0, 0), min(y1, height)), slice(max(x0, 0), min(x1, width))
            pixels[rows.start - y0:rows.stop - y0, cols.start - x0:cols.stop - x0] = \
                np.asarray(canvas.buffer_rgba())[rows, cols]
            mpl.image.imsave(fh, pixels, format="png", origin="upper", dpi=_DPI,
                             pil_kwargs={"compress_level": compress_level})
        else:
            fig.savefig(fh, format=path.suffix[1:] or "png", dpi=_DPI, bbox_inches="tight",
                        pil_kwargs={"compress_level": compress_level})
        fh.flush()
        os.fsync(fh.fileno())


def _new_staging(folder: Path) -> tuple[Path, str]:
    """A private staging folder for this run inside ``folder``, marked with a new run id.

    Only a folder holding the mark (:data:`_MARK_NAME`, a regular file with
    the run id) is this toolbox's: a user's folder that merely has the
    staging prefix in its name is never removed or read.
    """
    staging = Path(tempfile.mkdtemp(prefix=f"{_STAGING_PREFIX}{os.getpid()}-", dir=folder))
    run_id = f"{os.getpid()}-{secrets.token_hex(16)}"
    _write_bytes(staging / _MARK_NAME, run_id.encode("ascii"))
    return staging, run_id


def _run_id(path: Path) -> str:
    """The run id of a staging folder a run of this user made, or ``''`` if it is not one.

    It must be a real folder (not a symlink) owned by this user, holding the
    mark of :func:`_new_staging` as a regular file.
    """
    try:
        info = path.lstat()
        if not stat.S_ISDIR(info.st_mode) or (hasattr(os, "geteuid")
                                               and info.st_uid != os.geteuid()):
            return ""
        mark = path / _MARK_NAME
        info = mark.lstat()
        if not stat.S_ISREG(info.st_mode) or info.st_size > 100:
            return ""
        return mark.read_text(encoding="ascii").strip()
    except (OSError, ValueError):
        return ""


def _journal_plan(folder: Path, journal: Path, names: list[str]) -> tuple[str, list[str]]:
    """The staging folder and files a swap journal names, if this toolbox wrote it.

    A journal is trusted only if it is a regular file, names a staging folder
    of a run of this user (:func:`_run_id`) with the run id it records, and
    names only files of the report (``names``). Anything else (a forged
    journal, a staging folder that is a symlink out of ``folder``) is refused.

    Raises
    ------
    ReportOutputError
        If the journal is not one this toolbox wrote.
    """
    def refuse(why: str) -> ReportOutputError:
        return ReportOutputError(
            f"output folder {str(folder)!r} holds a swap journal {_SWAP_NAME} that no run of "
            f"lazyveh-ctrl wrote ({why}); check the folder and remove the journal")

    if not stat.S_ISREG(journal.lstat().st_mode):
        raise refuse("it is not a regular file")
    try:
        plan = json.loads(journal.read_text(encoding="utf-8"))
        staging, run_id, files = plan["staging"], plan["run"], plan["files"]
    except (ValueError, KeyError, TypeError):
        raise refuse("it is not a journal") from None
    if not (isinstance(staging, str) and staging.startswith(_STAGING_PREFIX)
            and Path(staging).name == staging and isinstance(run_id, str) and run_id
            and isinstance(files, list)):
        raise refuse("it is not a journal")
    foreign = [f for f in files if f not in names]
    if foreign:
        raise refuse(f"it names {_show(foreign[0])}, not a file of the report")
    if not os.path.lexists(folder / staging):  # all moved, or never staged: nothing to do
        return staging, []
    if _run_id(folder / staging) != run_id:
        raise refuse(f"its staging folder {_show(staging)} is not a folder of that run")
    return staging, files


def _show(name: str) -> str:
    return repr(name) if len(name) <= 80 else repr(name[:77] + "...")


def _recover(folder: Path, names: list[str]) -> None:
    """Finish the swap of a run killed while swapping, then remove dead runs' staging.

    Called with the lock held, so every staging folder of a run present is a
    dead run's. ``names`` are the report's files: the only ones a journal may
    name. Only staging folders a run made (:func:`_run_id`) are read or removed.

    Raises
    ------
    ReportOutputError
        If the folder holds a swap journal this toolbox did not write.
    """
    journal = folder / _SWAP_NAME
    if os.path.lexists(journal):
        staging, files = _journal_plan(folder, journal, names)
        for name in files:
            src = folder / staging / name
            if src.is_file() and not src.is_symlink():
                os.replace(src, folder / name)
        _fsync_dir(folder)
        journal.unlink()
    for path in folder.glob(_STAGING_PREFIX + "*"):
        if _run_id(path):
            shutil.rmtree(path, ignore_errors=True)


@contextlib.contextmanager
def _sigint_deferred():
    """Hold back SIGINT (in the main thread) until the block is done.

    If one came, raise ``KeyboardInterrupt`` after the block, saying that the
    new report was written (a non-default SIGINT handler gets the signal again).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:  # a handler not set from Python (None) cannot be put back: the default then
        signal.signal(signal.SIGINT, signal.SIG_DFL if previous is None else previous)
    if caught:
        if previous is signal.default_int_handler:
            raise KeyboardInterrupt("the new report was written")
        signal.raise_signal(signal.SIGINT)


def _swap(folder: Path, staging: Path, run_id: str, names: list[str]) -> None:
    """Move the finished files from ``staging`` over the report in ``folder``.

    Each file is replaced with :func:`os.replace` (a symlink in the folder is
    replaced, never written through). A journal written first names the set,
    so that a run killed in the middle of the renames is finished by the next.
    """
    plan = staging / "swap.json"
    _write_bytes(plan, json.dumps({"staging": staging.name, "run": run_id,
                                   "files": names}).encode())
    with _sigint_deferred():
        os.replace(plan, folder / _SWAP_NAME)
        _fsync_dir(folder)
        for name in names:
            os.replace(staging / name, folder / name)
        _fsync_dir(folder)
        os.unlink(folder / _SWAP_NAME)
    os.unlink(staging / _MARK_NAME)
    staging.rmdir()


def _draw(fig: _figures.Figure, results: _studies.Results, log: list[str]):
    """Draw one figure: (matplotlib figure, skip reason)."""
    reason = results.failure([n for n in fig.needs if n not in _studies.BASE_INPUTS])
    if reason:
        return _figures.placeholder(reason), reason
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            drawn, skipped = fig.plot(*(results[n] for n in fig.needs)), ""
        except _NUMERICAL_ERRORS as exc:
            skipped = _reason(exc)
            log.append(f"{fig.file}: skipped: {skipped}")
            drawn = _figures.placeholder(skipped)
    log.extend(f"{fig.file}: warning: {w.message}" for w in caught)
    return drawn, skipped


@contextlib.contextmanager
def _writing(folder: Path):
    """Report a failed write (disk full, folder removed) as the folder's problem."""
    try:
        yield
    except OSError as exc:
        raise ReportOutputError(f"cannot write the report into {str(folder)!r}: "
                                f"{exc.strerror or exc}") from None


def reproduce(vehicle: Vehicle | None = None, out: str | Path = "lazyveh-report",
              quick: bool = False, progress: bool | None = None, *,
              compare_chapter: bool = False) -> ReproductionResult:
    """Run every study of the chapter and write figures, numbers and the report.

    For the chapter's car (default) the report is the reproduction: every
    study at the chapter's speeds, and the table of the numbers the chapter
    prints with a verdict on each. For any other car it is a study of that
    car: its handling, gains and lags, the chapter's maneuvers and roads at
    the speeds its own numbers call for
    (:func:`~lazyveh_ctrl.report.studies.car_speeds`: Fig. 1.27 about its own
    tangent speed, steers from its own S_a, every run of an oversteer car
    below 95 % of its critical speed), every figure, and the table
    :func:`~lazyveh_ctrl.report.table.car_table` with no verdict against the
    chapter.

    Parameters
    ----------
    vehicle : Vehicle, optional
        The car; default the chapter's (``Vehicle.from_preset("chapter")``).
        A car with the chapter's parameters and tire counts as the chapter's
        whatever its name (:func:`~lazyveh_ctrl.report.studies.is_chapter_vehicle`).
    out : path
        Output folder, created if missing. The report's files (the figures
        and :data:`REPORT_FILES`) replace those of a previous report; other
        files in the folder are left alone.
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
    compare_chapter : bool, optional
        For another car: add a column with the chapter car's value of each
        row (its studies at the chapter's speeds run once more, about a
        second, once per process). No effect for the chapter's car.

    Returns
    -------
    ReproductionResult

    Raises
    ------
    OptionError
        If ``compare_chapter`` is not True or False (before anything runs).
    ReportOutputError
        Before any study runs, if ``out`` is empty, a file, under a file,
        cannot be created or written, holds a folder where a report file
        goes or a swap journal no run wrote, or another run is writing into
        it; later, if a write fails
        (the previous report is then kept).

    Notes
    -----
    **Safe writing.** The run takes the folder's lock (:data:`LOCK_NAME`,
    with its pid; the lock of a dead run is taken over), then writes every
    file into a staging folder inside ``out`` and, only when all of them are
    complete and flushed to disk, replaces the report's files with
    :func:`os.replace`: a symlink in ``out`` is replaced by the new file,
    never written through. A run interrupted (``KeyboardInterrupt``) or
    killed before that leaves the previous report byte for byte; the staging
    folder of a killed run is removed by the next run. The renames are named
    in a journal first, so a run killed among them is completed by the next
    run; a SIGINT during the renames is held until they are done. Each
    staging folder is marked with its run's id: only a marked real folder of
    this user is removed (a user's folder named like one is left alone), and
    a journal is followed only if it names such a folder of the run that
    wrote it and the report's own files; any other journal is refused.

    **Failing studies.** A study that cannot run for the vehicle (e.g. a
    speed above its critical speed) raises one of the library's bad-input
    errors; one whose numerics break down for the car (an
    :class:`ArithmeticError` or :class:`ValueError`, such as ``math domain
    error``) counts as failed in the same way. Every table row and figure
    that needs it is then skipped: the figure is written as a placeholder
    naming the reason, the table cell is ``-`` with the reason in its note,
    and the reason is logged in ``numbers.json``. A figure whose drawing
    fails so is a placeholder too. Any other exception is a real failure and
    propagates (and nothing is written). ``numbers.json`` is made from the
    studies before any figure is drawn, so it does not depend on the
    figures. Figures use the Agg backend.
    """
    start = time.perf_counter()
    car = Vehicle.from_preset("chapter") if vehicle is None else vehicle
    if not isinstance(car, Vehicle):
        raise TypeError(f"vehicle must be a Vehicle or None, got {type(vehicle).__name__}")
    check_option("compare_chapter", compare_chapter, (False, True))
    specs = tuple(_figures.FIGURES)
    names = [spec.file for spec in specs] + list(REPORT_FILES)
    folder, created = _output_folder(out)
    lock = _Lock(folder)
    staging, finished = None, False
    try:
        lock.acquire()
        _check_targets(folder, names)
        with _writing(folder):
            _recover(folder, names)
            staging, run_id = _new_staging(folder)
        result = _run(car, quick, progress, specs, folder, staging, run_id, names, start,
                      compare_chapter)
        finished = True
        return result
    finally:
        if staging is not None and staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
        lock.release()
        if created and not finished:
            with contextlib.suppress(OSError):  # only if it is still empty
                folder.rmdir()


def _run(car: Vehicle, quick: bool, progress: bool | None, specs: tuple, folder: Path,
         staging: Path, run_id: str, names: list[str], start: float,
         compare_chapter: bool = False) -> ReproductionResult:
    """The studies, the figures and the report files of :func:`reproduce`, swapped in."""
    import matplotlib
    import matplotlib.pyplot as plt

    stream = sys.stderr
    if progress is None:
        mode = "bar" if _isatty(stream) else "lines"
    else:
        mode = "bar" if progress else None
    basis = "chapter" if _studies.is_chapter_vehicle(car) else "car"
    results = _studies.Results(car, quick, {name: _guarded(study)
                                            for name, study in _studies.STUDIES.items()},
                               basis=basis)
    stages = _Progress(len(results.studies) + len(specs) + 1, mode, stream)
    previous = matplotlib.get_backend()
    plt.switch_backend("Agg")
    try:
        for name in results.studies:
            with stages.stage(name):
                results.evaluate(name)
        rows = table(results) if basis == "chapter" else []
        car_rows = study_table(results, compare_chapter) if basis == "car" else []
        speeds = (results["speeds"] if "speeds" in results.studies
                  and not results.failure("speeds") else None)
        numbers = _numbers(results, rows or car_rows)
        numbers_text = render_json(numbers)
        figures, figure_log = [], []
        for spec in specs:
            with stages.stage(spec.file):
                fig, skipped = _draw(spec, results, figure_log)
                try:
                    with _writing(folder):
                        _save_figure(fig, staging / spec.file, _QUICK_PNG if quick else 6)
                finally:
                    plt.close(fig)
                figures.append(FigureRecord(spec.file, spec.caption_text(quick, speeds),
                                            spec.chapter, skipped))
        with stages.stage("report files"):
            wall = time.perf_counter() - start
            log = numbers["log"] + figure_log
            notes = speeds.notes if basis == "car" and speeds is not None else ()
            sheet = (results["standard_tests"] if "standard_tests" in results.studies
                     and not results.failure("standard_tests") else ())
            pages = {"numbers.json": numbers_text,
                     "report.md": render_markdown(car, rows or car_rows, figures, log, quick,
                                                  wall, notes=notes, sheet=sheet),
                     "index.html": render_html(car, rows or car_rows, figures, log, quick, wall,
                                               staging, notes=notes, sheet=sheet)}
            with _writing(folder):
                for name, text in pages.items():
                    _write_bytes(staging / name, text.encode("utf-8"))
                _fsync_dir(staging)
                _swap(folder, staging, run_id, names)
    finally:
        stages.close()
        plt.close("all")
        try:
            plt.switch_backend(previous)
        except Exception:  # noqa: BLE001 - an unusable previous backend is not our failure
            pass
    return ReproductionResult(folder, car, quick, figures, rows, numbers, wall, basis, car_rows,
                              speeds)
