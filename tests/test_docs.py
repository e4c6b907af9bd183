"""The docs: docstring and page examples run, and the Sphinx site builds with -W.

The test extra installs the docs extra, so the Sphinx builds always run; a
missing Sphinx package fails with the command that installs it. The same
build by hand::

    python -m sphinx -W --keep-going -b html docs docs/_build/html
"""

import contextlib
import doctest
import importlib
import importlib.util
import inspect
import io
import pkgutil
import re
import shutil
import sys
import warnings
from pathlib import Path

import pytest

import lazyveh_ctrl

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
DOCS_EXTRA = ("sphinx", "numpydoc", "sphinx_gallery", "pydata_sphinx_theme")


def _modules():
    names = ["lazyveh_ctrl"]
    for info in pkgutil.walk_packages(lazyveh_ctrl.__path__, "lazyveh_ctrl."):
        leaf = info.name.rsplit(".", 1)[-1]
        if not leaf.startswith("_") and ".presets" not in info.name:
            names.append(info.name)
    return names


MODULES = _modules()


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, name, globs=dict(vars(module))):
        runner.run(test)
    failed, _ = runner.summarize(verbose=False)
    assert failed == 0, f"{failed} docstring example(s) of {name} failed (see output above)"


def _planned(module, public):
    """A lazy export whose module is not written yet (listed ahead in __init__)."""
    exports = getattr(module, "_EXPORTS", {})
    if public in exports:
        return importlib.util.find_spec(f"{module.__name__}.{exports[public]}") is None
    if public in getattr(module, "_SUBMODULES", ()):
        return importlib.util.find_spec(f"{module.__name__}.{public}") is None
    return False


def _missing_docs_extra():
    return [m for m in DOCS_EXTRA if importlib.util.find_spec(m) is None]


#: What a build generates into its source folder (docs/conf.py, sphinx-gallery).
_GENERATED = shutil.ignore_patterns("_build", "_gallery_src", "auto_examples", "generated",
                                    "modules", "gen_modules", "toc.rst.inc",
                                    "reproduction_table.inc", "sg_execution_times.rst")


@contextlib.contextmanager
def _young_collections_only():
    """The cyclic collector's young generation only, for the length of a build.

    The build keeps every page's environment alive to its end, so the middle and
    old generations' passes (24 and 2 of them in one build) walk a growing heap that is
    mostly live, while the young passes free docutils' short-lived cycles. Measured
    on one build: collector 2.6 -> 0.8 CPU-s, peak RSS 311 -> 335 MB. The usual
    thresholds come back after it, and with them the next full pass.
    """
    import gc

    thresholds = gc.get_threshold()
    gc.set_threshold(thresholds[0], 1000, 1000)
    try:
        yield
    finally:
        gc.set_threshold(*thresholds)


def _sphinx(builder, tmp_path, monkeypatch):
    """Build a copy of docs/ in ``tmp_path`` (nothing is written into the source tree).

    In this process (``sphinx.cmd.build.build_main``, what ``python -m sphinx`` runs),
    which has imported the package already. Returns the output folder and the copy,
    which holds the generated API pages.
    """
    missing = _missing_docs_extra()
    assert not missing, (f"docs extra not installed (missing {', '.join(missing)}); "
                         'pip install ".[test]" installs it')
    from sphinx.cmd.build import build_main

    source = shutil.copytree(DOCS, tmp_path / "docs", ignore=_GENERATED)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("LAZYVEH_CTRL_DOCS_ROOT", str(ROOT))
    monkeypatch.setattr(sys, "path", list(sys.path))  # conf.py puts the checkout first
    monkeypatch.chdir(ROOT)
    argv = [
        "-W",
        "--keep-going",
        "-q",
        # The examples run once per test run, in tests/test_examples.py.
        "-D",
        "plot_gallery=0",
        "-b",
        builder,
        "-d",
        str(tmp_path / "doctrees"),
        str(source),
        str(tmp_path / builder),
    ]
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err), _young_collections_only():
        status = build_main(argv)
    assert status == 0, out.getvalue()[-4000:] + err.getvalue()[-6000:]
    return tmp_path / builder, source


def test_html_builds_with_warnings_as_errors(tmp_path, monkeypatch):
    out, source = _sphinx("html", tmp_path, monkeypatch)
    for page in (
        "index",
        "getting_started",
        "theory",
        "tutorials/index",
        "reproduction",
        "file_formats",
        "api/index",
        "design",
        "auto_examples/index",
    ):
        assert (out / f"{page}.html").is_file(), page
    # Every example of the gallery ran and has its page.
    for example in sorted((ROOT / "examples").glob("*.py")):
        assert (out / "auto_examples" / f"{example.stem}.html").is_file(), example.name
    # Every public name of every module is on its API page, and the page links it
    # to the anchor where it is documented (one page per module, objects inline).
    for name in MODULES:
        page = (source / "api" / "modules" / f"{name}.rst").read_text(encoding="utf-8")
        html = (out / "api" / "modules" / f"{name}.html").read_text(encoding="utf-8")
        module = importlib.import_module(name)
        for public in getattr(module, "__all__", []):
            if _planned(module, public):
                continue
            assert public in page, f"{name}.{public} missing from the API reference"
            if not inspect.ismodule(getattr(module, public)):
                assert re.search(rf'href="[^"]*#lazyveh_ctrl[\w.]*\.{public}"', html), \
                    f"{name}.{public} not linked to its documentation"


PAGES = sorted(p.relative_to(DOCS).as_posix() for p in
               [*DOCS.glob("*.rst"), *DOCS.glob("tutorials/*.rst")])


@pytest.mark.parametrize("page", PAGES)
def test_doctest_blocks_of_the_pages_pass(page):
    """Every ``>>>`` block of a page runs, in one namespace per page, with its own imports.

    Python's doctest on the page's text (what ``sphinx -b doctest`` runs, in a
    fraction of the time): the pages have no ``testsetup`` and no global setup,
    so each block is copy-pasteable as shown.
    """
    path = DOCS / page
    result = doctest.testfile(str(path), module_relative=False, report=False,
                              optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} example(s) of {page} failed (see output)"
    if ".. doctest::" in path.read_text(encoding="utf-8"):
        assert result.attempted > 0, f"{page} has doctest blocks but none ran"
