"""Sphinx configuration of the lazyveh-ctrl docs.

Build (offline, warnings are errors)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

Two things are generated here before Sphinx reads the sources, both into
git-ignored folders of this docs folder (the tests build a copy of it, with
``LAZYVEH_CTRL_DOCS_ROOT`` naming the checkout):

* ``api/modules/`` -- one page per public module of the package: a summary
  table of every name of its ``__all__`` (so a new module or a new public
  name shows up in the API reference without editing the docs), then each
  object it owns documented in full on the same page. Each object is
  documented once, under its shortest public name: ``lazyveh_ctrl.Vehicle``
  (on the ``lazyveh_ctrl`` page), not ``lazyveh_ctrl.vehicle.Vehicle``; its
  home module's page links to it. One page per module, not per object: the
  ~50 pages cost a fraction of the ~470 that one page per object made (each
  page renders the site's navigation), and every name keeps its anchor.
* ``_gallery_src/`` -- a copy of ``../examples`` with the gallery header
  ``gallery_header.rst``, which sphinx-gallery runs and renders into
  ``auto_examples/``.
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import inspect
import os
import pkgutil
import re
import shutil
import sys
from pathlib import Path

from sphinx.pycode import ModuleAnalyzer

os.environ.setdefault("MPLBACKEND", "Agg")
import matplotlib  # noqa: E402

matplotlib.use("Agg")

HERE = Path(__file__).resolve().parent
# The checkout whose package and examples are documented: the folder above this
# one, or LAZYVEH_CTRL_DOCS_ROOT when the docs are built from a copy of docs/
# (tests/test_docs.py builds a copy in a temporary folder, so that the files
# generated below are not written into the source tree).
ROOT = Path(os.environ.get("LAZYVEH_CTRL_DOCS_ROOT", HERE.parent)).resolve()
sys.path.insert(0, str(ROOT))

import lazyveh_ctrl  # noqa: E402

# -- project -----------------------------------------------------------------
project = "lazyveh-ctrl"
author = "lazyveh-ctrl developers"
copyright = "lazyveh-ctrl developers"  # noqa: A001
release = lazyveh_ctrl.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.doctest",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

exclude_patterns = [
    "_build",
    "_gallery_src",
    "_generated",  # fragments pulled in with ``.. include::``
    "gallery_header.rst",
    "**.ipynb_checkpoints",
    "auto_examples/*.ipynb",
    "auto_examples/*.py",
    "auto_examples/*.zip",
    "auto_examples/*.json",
    "auto_examples/*.md5",
]
root_doc = "index"
default_role = "py:obj"
nitpicky = False

# -- autodoc / autosummary / numpydoc -----------------------------------------
# numpydoc loads autosummary; it has nothing to generate (no object pages).
autosummary_generate = False
autodoc_typehints = "none"  # numpydoc already states the types
autodoc_member_order = "bysource"
autodoc_default_options = {"exclude-members": "__init__"}
autodoc_use_type_comments = False  # the package has none: skip parsing each function's source
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_attributes_as_param_list = True
numpydoc_validation_checks: set[str] = set()

# -- doctest -------------------------------------------------------------------
# Only the explicit ``.. doctest::`` blocks of the pages run under
# ``-b doctest``; the docstring examples run in tests/test_docs.py with the
# module's own namespace, as pytest would.
doctest_test_doctest_blocks = ""
# No doctest_global_setup: every block shows its own imports (copy-pasteable).

# -- HTML ------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"lazyveh-ctrl {release}"
html_static_path: list[str] = []
html_show_sourcelink = False
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_sidebars = {"**": ["sidebar-nav-bs"]}

# -- sphinx-gallery ------------------------------------------------------------


def _stage_gallery() -> Path:
    """Copy ../examples with the gallery header (examples/ has none of its own)."""
    src, dst = ROOT / "examples", HERE / "_gallery_src"
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    has_header = any(
        (dst / f"{stem}.{ext}").exists()
        for stem in ("GALLERY_HEADER", "README")
        for ext in ("rst", "txt")
    )
    if not has_header:
        shutil.copy2(HERE / "gallery_header.rst", dst / "GALLERY_HEADER.rst")
    return dst


sphinx_gallery_conf = {
    "examples_dirs": str(_stage_gallery()),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"\.py$",  # run every example, not only plot_*.py
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "image_scrapers": ("matplotlib",),
    "matplotlib_animations": False,
    "show_memory": False,
    "show_signature": False,
    "capture_repr": ("_repr_html_", "__repr__"),
    "reset_modules": ("matplotlib",),
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
}

# -- API pages, generated from __all__ ---------------------------------------------


def _definitions_when_asked() -> None:
    """Let Sphinx's module analyzer find where each definition lies only when asked.

    ``ModuleAnalyzer`` parses each documented module twice: once from its syntax
    tree (attribute docs, annotations, the source order of the members: what
    autodoc reads) and once token by token (the line range of each class and
    function). Only ``find_tags`` returns the second, for ``literalinclude
    :pyobject:`` and viewcode, neither of which this site uses; the token pass was
    about a tenth of the build's CPU. Here it runs on a module's first
    ``find_tags`` call, with the same result.
    """
    from sphinx.pycode import ModuleAnalyzer, parser

    if getattr(parser.Parser.parse, "_lazyveh", False):
        return

    def parse(self) -> None:
        self.parse_comments()  # self.definitions stays {} until find_tags

    def find_tags(self):
        self.analyze()
        if not getattr(self, "_lazyveh_tags", False):
            found = parser.Parser(self.code)
            found.parse_definition()
            self.tags, self._lazyveh_tags = found.definitions, True
        return self.tags

    parse._lazyveh = True
    parser.Parser.parse = parse
    ModuleAnalyzer.find_tags = find_tags


# Before the API pages below, whose ModuleAnalyzer calls parse every module (and keep
# the parse in Sphinx's cache for the build): patched in setup(), it came too late.
_definitions_when_asked()


API_DIR = HERE / "api" / "modules"  # module pages, written below
STUB_DIR = HERE / "api" / "generated"  # object pages of older builds: removed


def _public_modules() -> list[str]:
    """Every module of the package except private ones and ``__main__``."""
    names = ["lazyveh_ctrl"]
    for info in pkgutil.walk_packages(lazyveh_ctrl.__path__, "lazyveh_ctrl."):
        leaf = info.name.rsplit(".", 1)[-1]
        if leaf.startswith("_") or ".presets" in info.name:
            continue
        names.append(info.name)
    return names


def _exists(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:
        return False


def _public_names(mod) -> list[tuple[str, object]]:
    """``(name, object)`` for each name of ``__all__`` that can be loaded.

    A lazy export whose module is not written yet (a planned module listed
    in the package's export table) is left out; any other import error
    propagates and fails the build.
    """
    out = []
    for name in getattr(mod, "__all__", []):
        try:
            obj = getattr(mod, name)
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith("lazyveh_ctrl") and not _exists(exc.name):
                continue
            raise
        except AttributeError:
            target = getattr(mod, "_EXPORTS", {}).get(name)
            planned = target is not None and not _exists(f"{mod.__name__}.{target}")
            planned = planned or (
                name in getattr(mod, "_SUBMODULES", ()) and not _exists(f"{mod.__name__}.{name}")
            )
            if planned:
                continue
            raise
        out.append((name, obj))
    return out


def _title(text: str, char: str = "=") -> str:
    return f"{text}\n{char * len(text)}\n"


def _summary(obj, attr_doc: list[str] | None) -> str:
    """The first sentence of an object's docstring (a constant's ``#:`` comment).

    What autosummary's table shows, without loading each object a second time
    through autodoc and numpydoc (the objects are documented below the table).
    The sentence ends at the first period followed by a space outside inline
    markup (an even number of backquotes before it).
    """
    if inspect.isclass(obj) or inspect.isroutine(obj):
        doc = inspect.getdoc(obj) or ""
    else:
        doc = "\n".join(attr_doc or [])
    text = " ".join(doc.strip().split("\n\n")[0].split())
    for match in re.finditer(r"\.(\s|$)", text):
        head = text[: match.start() + 1]
        if head.count("`") % 2 == 0:
            return head
    return text


def _summary_table(rows: list[tuple[str, str, str]]) -> list[str]:
    """A two-column table: each name linked to its documentation, and its summary."""
    lines = [".. list-table::", "   :class: autosummary longtable", ""]
    for shown, target, summary in rows:
        lines += [f"   * - :py:obj:`{shown} <{target}>`", f"     - {summary}".rstrip()]
    return lines + [""]


def _resolve(dotted: str):
    """The object a canonical name (module path, then attribute) refers to."""
    modname, name = dotted.rsplit(".", 1)
    return getattr(importlib.import_module(modname), name)


def _data_home(name: str, obj, modules: list[str]) -> str | None:
    """Where a re-exported constant is documented: the module whose ``#:`` comment it has.

    ``plant.CRITICAL_FRACTION`` is ``core.conventions.CRITICAL_FRACTION``
    (imported); documented on the plant's page, it would show the docstring
    of ``float``.
    """
    for modname in modules:
        mod = importlib.import_module(modname)
        if (name in getattr(mod, "__all__", ()) and getattr(mod, name, None) is obj
                and ("", name) in ModuleAnalyzer.for_module(modname).find_attr_docs()):
            return f"{modname}.{name}"
    return None


def _directive(name: str, obj) -> list[str]:
    """The autodoc directive that documents ``obj`` on its module's page."""
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        return [f".. autoexception:: {name}", ""]
    if inspect.isclass(obj):
        return [f".. autoclass:: {name}", "   :members:", "   :show-inheritance:", ""]
    if inspect.isroutine(obj):
        return [f".. autofunction:: {name}", ""]
    return [f".. autodata:: {name}", ""]


def _write_api_pages() -> list[str]:
    """Write one page per public module; return their docnames in order."""
    for folder in (API_DIR, STUB_DIR):
        if folder.exists():
            shutil.rmtree(folder)
    API_DIR.mkdir(parents=True)
    modules = _public_modules()
    # Namespaces that re-export come first so that their names are canonical.
    order = ["lazyveh_ctrl", "lazyveh_ctrl.plotting"] + [
        m for m in modules if m not in ("lazyveh_ctrl", "lazyveh_ctrl.plotting")
    ]
    canonical: dict[int, str] = {}
    pages: dict[str, str] = {}
    for modname in order:
        mod = importlib.import_module(modname)
        attr_docs = ModuleAnalyzer.for_module(modname).find_attr_docs()
        own, elsewhere, submodules = [], [], []
        for name, obj in _public_names(mod):
            if inspect.ismodule(obj):
                submodules.append(obj.__name__)
                continue
            shareable = inspect.isclass(obj) or inspect.isfunction(obj)
            if shareable and id(obj) in canonical:
                elsewhere.append(canonical[id(obj)])
                continue
            if shareable:
                canonical[id(obj)] = f"{modname}.{name}"
            elif ("", name) not in attr_docs and (home := _data_home(name, obj, modules)):
                elsewhere.append(home)  # a re-exported constant: its #: comment is there
                continue
            own.append(name)
        children = sorted(m for m in modules if m.rsplit(".", 1)[0] == modname and m != modname)
        submodules = sorted(set(submodules) | set(children))
        lines = [
            _title(modname),
            f".. automodule:: {modname}",
            "   :no-members:",
            "",
            f".. currentmodule:: {modname}",
            "",
        ]
        if own:
            lines += _summary_table(
                [(n, f"{modname}.{n}", _summary(getattr(mod, n), attr_docs.get(("", n))))
                 for n in own])
        if elsewhere:
            lines += ["Also public here, documented once on another page:", ""]
            lines += _summary_table(
                [(n.rsplit(".", 1)[-1], n, _summary(_resolve(n), None)) for n in elsewhere])
        if submodules:
            lines += ["Submodules: " + ", ".join(f":mod:`{m}`" for m in submodules), ""]
        for name in own:
            lines += _directive(name, getattr(mod, name))
        (API_DIR / f"{modname}.rst").write_text("\n".join(lines), encoding="utf-8")
        pages[modname] = f"modules/{modname}"
    return [pages[m] for m in modules]


def _write_api_index(docnames: list[str]) -> None:
    toc = [".. toctree::", "   :maxdepth: 1", ""] + [f"   {d}" for d in docnames]
    (HERE / "api" / "toc.rst.inc").write_text("\n".join(toc) + "\n", encoding="utf-8")


_write_api_index(_write_api_pages())

# -- reproduction table ------------------------------------------------------------
# docs/_generated/reproduction_table.rst (and docs/reproduction.md) are written
# by ``lazyveh-ctrl reproduction-docs docs`` from the report's table of the
# chapter's vehicle; the printed values come from
# lazyveh_ctrl/presets/chapter_printed.toml. reproduction.rst includes the
# table through this small file, which says how to make it while it does not
# exist yet.

REPRODUCTION_TABLE = HERE / "_generated" / "reproduction_table.rst"


def _write_reproduction_include() -> None:
    if REPRODUCTION_TABLE.is_file():
        text = ".. include:: /_generated/reproduction_table.rst\n"
    else:
        text = (
            ".. note::\n\n"
            "   This build has no reproduction table: it is written into\n"
            "   ``docs/_generated/reproduction_table.rst`` by ``lazyveh-ctrl\n"
            "   reproduction-docs docs`` and included here when that file exists.\n"
            "   Run it, then rebuild the docs; the same table is in\n"
            "   ``lazyveh-report/report.md`` and ``lazyveh-report/index.html``\n"
            "   written by ``lazyveh-ctrl reproduce``.\n"
        )
    (HERE / "reproduction_table.inc").write_text(text, encoding="utf-8")


_write_reproduction_include()


# -- numpydoc's template, compiled once ------------------------------------------------


def _numpydoc_template_once() -> None:
    """Let numpydoc compile its docstring template once per build, not once per docstring.

    numpydoc's ``get_doc_object`` builds a new jinja environment and compiles
    ``numpydoc_docstring.rst`` for each of the ~2000 docstrings and signatures
    it processes (about a third of the build's CPU). The replacement keeps its
    loader (the builder's template path, else numpydoc's own folder) and
    reuses the compiled template; the rendered text is the same.
    """
    from numpydoc import docscrape, docscrape_sphinx, numpydoc

    original = docscrape_sphinx.get_doc_object
    templates: dict[int, object] = {}

    def get_doc_object(obj, what=None, doc=None, config=None, builder=None):
        config = {} if config is None else config
        if id(builder) not in templates:
            probe: dict = {}
            original(None, what="object", doc="", config=probe, builder=builder)
            templates[id(builder)] = probe["template"]
        config["template"] = templates[id(builder)]
        return docscrape.get_doc_object(
            obj, what=what, doc=doc, config=config,
            class_doc=docscrape_sphinx.SphinxClassDoc,
            func_doc=docscrape_sphinx.SphinxFunctionDoc,
            obj_doc=docscrape_sphinx.SphinxObjDoc,
        )

    numpydoc.get_doc_object = get_doc_object


def _stem_each_word_once() -> None:
    """Let the search index stem each distinct word once, not once per page.

    Sphinx memoises the English stemmer within one page only, and the pages
    share most of their words (stemming was ~6 % of the build's profile). The
    stems, and so the search index, are the same.
    """
    from sphinx.search.en import SearchEnglish

    if not hasattr(SearchEnglish.stem, "cache_info"):
        SearchEnglish.stem = functools.lru_cache(maxsize=None)(SearchEnglish.stem)


def _transitions_made_once() -> None:
    """Let docutils make each state class's transition table once, not once per state object.

    Every nested list parse (about 5,000 in one build) builds a state machine of
    all ~28 reStructuredText states, and each state makes its transitions from
    their names: looks up and checks each pattern, takes its bound method, names
    the next state (about a seventh of the instructions of building a machine,
    callgrind). Here a class's names, patterns and next states are made once,
    and each new state object gets them with its own bound methods, as
    ``State.make_transition`` gives them.
    """
    from docutils import statemachine

    make = statemachine.State.make_transitions
    if getattr(make, "_lazyveh", False):
        return
    made: dict = {}

    def make_transitions(self, name_list):
        key = (type(self), id(name_list))
        hit = made.get(key)
        if hit is None or hit[0] is not name_list or hit[1] != tuple(name_list):
            names, transitions = make(self, name_list)
            made[key] = (name_list, tuple(name_list), tuple(names),
                         tuple((n, p, s) for n, (p, _, s) in transitions.items()))
            return names, transitions
        return list(hit[2]), {n: (p, getattr(self, n), s) for n, p, s in hit[3]}

    make_transitions._lazyveh = True
    statemachine.State.make_transitions = make_transitions


def _debug_messages_dropped_early(verbosity: int) -> None:
    """Let Sphinx drop its debug messages at the logger when no handler would show them.

    Sphinx sets its logger to DEBUG and lets each handler filter by the
    verbosity, so every ``logger.debug`` (about 13,000 in one build, one per
    event emitted) makes a log record that no handler writes below ``-vv``.
    """
    import logging

    from sphinx.util.logging import NAMESPACE, VERBOSITY_MAP

    if verbosity < 2:  # -vv and more show them: the logger stays at DEBUG
        logging.getLogger(NAMESPACE).setLevel(VERBOSITY_MAP[max(verbosity, 0)])



def setup(app) -> None:
    """Sphinx's hook for conf.py, called after the extensions are set up."""
    _numpydoc_template_once()
    _stem_each_word_once()
    _transitions_made_once()
    _debug_messages_dropped_early(app.verbosity)
