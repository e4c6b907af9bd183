import os
import sys


def _do_not_rewrite_hypothesis():
    """Let hypothesis import as a plain library, without pytest's assertion rewriting.

    pytest rewrites the asserts of every module of a plugin's distribution, and
    hypothesis ships its pytest plugin: so its ~80 library modules are parsed and
    rewritten at start-up in every process (the xdist controller and each worker), and
    under PYTHONDONTWRITEBYTECODE never cached (about 0.8 CPU-s a process). Its own
    internal asserts gain nothing from it; its plugin module stays rewritten. The
    rewriting hook's marks are pytest internals: without them this does nothing.
    """
    for hook in sys.meta_path:
        marked = getattr(hook, "_must_rewrite", None)
        if isinstance(marked, set) and "hypothesis" in marked and "hypothesis" not in sys.modules:
            marked.discard("hypothesis")
            getattr(hook, "_marked_for_rewrite_cache", {}).clear()


_do_not_rewrite_hypothesis()

# One BLAS thread per test process. pytest-xdist already runs one worker per core;
# OpenBLAS's own threads then spin-wait for a core on every small matrix product
# (a 4x4 expm costs about 8x the CPU time with the default threads on 2 cores).
# Set before numpy is imported; the workers and the subprocesses inherit it.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("MPLBACKEND", "Agg")
if os.environ["MPLBACKEND"].lower() != "agg" or "matplotlib" in sys.modules:
    # matplotlib reads MPLBACKEND when imported: only another backend, or an earlier
    # import, needs forcing (and the xdist controller never imports matplotlib)
    import matplotlib

    matplotlib.use("Agg")

import gc  # noqa: E402

import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

# The cyclic garbage collector, tuned for a test process. Python's default
# threshold (a young collection every 700 net allocations) suits a long-lived
# application's heap; a test process allocates millions of short-lived objects
# (docutils' nodes, matplotlib's artists, sympy's expressions), and a young
# collection per 10,000 of them finds the same garbage with fewer passes. The
# generations above are unchanged. (About a quarter of the Sphinx build's CPU
# was the collector's with the defaults.)
gc.set_threshold(10_000, *gc.get_threshold()[1:])

settings.register_profile("lazyveh", derandomize=True, deadline=None, max_examples=60)
settings.load_profile("lazyveh")


# -- the test modules' assertion rewriting, done once for all xdist workers ------------
# pytest rewrites the asserts of each test module it imports (about 2 CPU-s for this
# folder) and caches the result in a .pyc, except under PYTHONDONTWRITEBYTECODE, when
# every worker rewrites every module again. Here the controller makes one folder per
# run (removed at its end); each worker reads a module's rewritten code from it when
# another worker has put it there, and puts there what it rewrites. The second worker
# starts from the other end of the list, so the two meet in the middle. The code is
# pytest's own (its rewriter, its checked-hash .pyc format): what runs is the same.
_SHARED_PYC = "LAZYVEH_TESTS_REWRITTEN"
_TESTS = os.path.dirname(os.path.abspath(__file__))


def _rewriter():
    """pytest's rewrite module if it has what the sharing uses, else None."""
    try:
        from _pytest.assertion import rewrite
    except ImportError:  # pragma: no cover - another pytest
        return None
    names = ("get_cache_dir", "_rewrite_test", "_write_pyc_fp", "PYC_TAIL")
    return rewrite if all(hasattr(rewrite, n) for n in names) else None


def _share_rewritten_modules(config, folder: str) -> None:
    """In an xdist worker: read and write rewritten test modules in ``folder``."""
    from pathlib import Path

    rewrite = _rewriter()
    if rewrite is None or config.getoption("assertmode") != "rewrite":
        return
    shared = Path(folder)
    own_cache_dir, rewrite_test = rewrite.get_cache_dir, rewrite._rewrite_test

    def ours(path) -> bool:
        return os.path.dirname(os.path.abspath(path)) == _TESTS

    def pyc(path) -> Path:
        return shared / (Path(path).name[:-3] + rewrite.PYC_TAIL)

    def cache_dir(path):
        return shared if ours(path) else own_cache_dir(path)

    def rewrite_and_share(path, config):
        source_hash, co = rewrite_test(path, config)
        if ours(path):  # written whole, then renamed: a reader sees all of it or none
            part = f"{pyc(path)}.{os.getpid()}"
            with open(part, "wb") as f:
                rewrite._write_pyc_fp(f, source_hash, co)
            os.replace(part, pyc(path))
        return source_hash, co

    rewrite.get_cache_dir, rewrite._rewrite_test = cache_dir, rewrite_and_share
    if config.workerinput.get("workerid") == "gw1":
        for path in sorted(Path(_TESTS).glob("test_*.py"), reverse=True):
            if pyc(path).exists():  # the first worker got here from the other end
                break
            rewrite_and_share(path, config)


def pytest_configure(config):
    if hasattr(config, "workerinput"):  # an xdist worker
        if os.environ.get(_SHARED_PYC):
            _share_rewritten_modules(config, os.environ[_SHARED_PYC])
    elif isinstance(workers := config.getoption("numprocesses", 0), int) and workers > 1 \
            and sys.dont_write_bytecode and _rewriter() is not None:
        import tempfile

        os.environ[_SHARED_PYC] = config._lazyveh_pyc = tempfile.mkdtemp(prefix="lazyveh-pyc-")


def pytest_unconfigure(config):
    folder = getattr(config, "_lazyveh_pyc", None)
    if folder:
        import shutil

        shutil.rmtree(folder, ignore_errors=True)
        os.environ.pop(_SHARED_PYC, None)


def pytest_collection_finish(session):
    """Move what the collection built into the collector's permanent generation.

    The modules, the test functions and their parameters live to the end of the
    session: each full collection of the tests would otherwise walk them all again
    (they are most of a worker's heap after collecting ~1200 tests). Collected
    first, so no garbage is frozen; objects made later are collected as usual.
    """
    gc.collect()
    gc.freeze()


@pytest.fixture
def chapter_car():
    from lazyveh_ctrl import Vehicle

    return Vehicle.from_preset("chapter")


@pytest.fixture
def rng():
    import numpy as np

    return np.random.default_rng(20261213)


def random_vehicles(rng, n, spread=0.2, base=None):
    """Seeded random vehicles around the chapter car (+-spread)."""
    from lazyveh_ctrl import Vehicle

    base = base or Vehicle.from_preset("chapter")
    out = []
    for _ in range(n):
        f = 1 + spread * rng.uniform(-1, 1, 6)
        out.append(Vehicle(*(base.params * f)))
    return out


_REPORT_MODULES = {"test_report", "test_report_car"}
# What derives the bicycle model with sympy (``symbolic.derive``: about 1.4 CPU-s
# the first time in a process, cached after) runs on one worker, which derives it once.
_SYMPY_MODULES = {"test_symbolic", "test_tires"}
_SYMPY_TESTS = {"test_example_runs[symbolic_derivation.py]",
                "test_docstring_examples[lazyveh_ctrl.symbolic]"}
# What runs the numba kernels (kernel="numba") runs on one worker, which imports numba
# and starts its compiler once (about 0.4 CPU-s a process), compiling each kernel once.
_NUMBA_MODULES = {"test_accel"}
_NUMBA_TESTS = {"test_numba_kernel_agrees_with_numpy_and_gives_each_car_as_alone",
                "test_simulate_takes_the_kernel_of_its_fast_engine_only"}


def pytest_collection_modifyitems(config, items):
    """Tests that share a module- or session-scoped fixture run on one xdist worker.

    Each worker process computes such a fixture for itself: spread over two workers,
    the session's quick report (about 8 CPU-s) or a module's Monte Carlo would be
    computed twice. With ``--dist loadgroup`` (pyproject's addopts) the tests of one
    ``xdist_group`` go to one worker; the others are spread one by one. The report's
    test modules join the quick report's group: their module fixtures and the chapter
    car's studies, which the library runs once per process, are shared there. The
    tests that derive the model with sympy share one worker too (a process cache). So
    do the tests that run the numba kernels (one numba import and compiler start).
    """
    for item in items:
        defs = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
        # ours only (a plugin's, such as tmp_path_factory, has no baseid)
        scopes = {fixturedef.scope for chain in defs.values() for fixturedef in chain
                  if fixturedef.baseid}
        if "quick_report" in defs or item.module.__name__ in _REPORT_MODULES:
            item.add_marker(pytest.mark.xdist_group("quick_report"))
        elif "fresh_python" in defs:  # one worker starts the servers
            item.add_marker(pytest.mark.xdist_group("fresh_python"))
        elif item.module.__name__ in _SYMPY_MODULES or item.name in _SYMPY_TESTS:
            item.add_marker(pytest.mark.xdist_group("sympy"))
        elif item.module.__name__ in _NUMBA_MODULES or item.name in _NUMBA_TESTS:
            item.add_marker(pytest.mark.xdist_group("numba"))
        elif "module" in scopes or "session" in scopes:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture
def random_cars(rng):
    return lambda n, spread=0.2: random_vehicles(rng, n, spread)


@pytest.fixture(scope="session")
def fresh_python():
    """Fresh interpreters for the import checks, forked from one server per preload.

    See ``tests/_fresh.py``: ``fresh_python.run(code)`` is ``python -c code``,
    ``fresh_python.cli(argv)`` is ``python -m lazyveh_ctrl argv``; each returns the
    exit code, the output and the modules the process ended with (and ``cpu``, the
    child's CPU-s: the servers' CPU reaches the session's RUSAGE_CHILDREN only when
    they exit, at the session's end).
    """
    from _fresh import FreshPython

    fresh = FreshPython()
    yield fresh
    fresh.close()


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory):
    """The session's one quick reproduction, default ``progress``, stderr not a terminal.

    Shared by the report tests and the interrupted-run tests (which copy its
    folder as "the previous report"). Each figure's layout is checked as it is
    saved, on the renderer of its final draw (so no figure is drawn twice):
    ``layout[file]`` lists its overlapping texts and its axis labels without a
    unit. Returns ``(result, stderr, layout)``.
    """
    import contextlib
    import io

    from _layout import _layout_problems

    from lazyveh_ctrl import report
    from lazyveh_ctrl.report import run

    out = tmp_path_factory.mktemp("report")
    err = io.StringIO()
    layout = {}
    save = run._save_figure

    def checked(fig, path, *args):
        def on_draw(event):  # the last draw is the one in the file
            layout[path.name] = _layout_problems(fig, event.renderer)

        cid = fig.canvas.mpl_connect("draw_event", on_draw)
        try:
            save(fig, path, *args)
        finally:
            fig.canvas.mpl_disconnect(cid)

    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stderr(err):
        mp.setattr(run, "_save_figure", checked)
        result = report.reproduce(out=out, quick=True)
    return result, err.getvalue(), layout
