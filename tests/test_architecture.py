"""The layer contract: the core is pure numpy/scipy; imports point one way."""

import ast
import pathlib
import shutil
import subprocess
import sys

PACKAGE = pathlib.Path(__file__).parent.parent / "lazyveh_ctrl"
FORBIDDEN_IN_CORE = {"control", "matplotlib", "sympy"}
OUTSIDE = {"plotting", "cli", "report"}


def _imports(path, package):
    """Absolute names of the modules that ``path`` (a module of ``package``) imports."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield from _imports_of(node, package)


def core_violations(core_dir):
    """Imports in the core that leave it: not numpy/scipy/stdlib, core or errors."""
    bad = []
    for path in sorted(core_dir.glob("*.py")):
        for name in _imports(path, "lazyveh_ctrl.core"):
            top = name.split(".")[0]
            upward = top == "lazyveh_ctrl" and not (
                name == "lazyveh_ctrl.core" or name.startswith("lazyveh_ctrl.core.")
                or name == "lazyveh_ctrl.errors")
            if top in FORBIDDEN_IN_CORE or upward:
                bad.append(f"core/{path.name} imports {name}")
    return bad


def test_core_is_pure_numpy():
    assert core_violations(PACKAGE / "core") == []


def test_core_check_catches_upward_imports(tmp_path):
    """The check above can fail: absolute and relative upward imports are both caught."""
    (tmp_path / "ok.py").write_text("import numpy\nfrom lazyveh_ctrl.core.model import x\n"
                                    "from ..errors import LazyVehError\nfrom . import model\n")
    assert core_violations(tmp_path) == []
    (tmp_path / "up.py").write_text("from lazyveh_ctrl.plant import lateral_plant\n"
                                    "from ..vehicle import Vehicle\nimport control\n")
    assert core_violations(tmp_path) == [
        "core/up.py imports lazyveh_ctrl.plant",
        "core/up.py imports lazyveh_ctrl.vehicle",
        "core/up.py imports control",
    ]


def outside_layer_imports(path, package="lazyveh_ctrl"):
    """Imports of matplotlib or the outside layer in a systems-layer module.

    A result's ``plot`` method may import ``lazyveh_ctrl.plotting`` inside
    itself (python-control's ``TimeResponseData.plot``); nothing else may.
    """
    tree = ast.parse(path.read_text())
    in_plot = {id(node) for fn in ast.walk(tree)
               if isinstance(fn, ast.FunctionDef) and fn.name == "plot"
               for node in ast.walk(fn)}
    bad = []
    for node in ast.walk(tree):
        if not isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        for name in _imports_of(node, package):
            parts = name.split(".")
            deferred_plot = id(node) in in_plot and parts[:2] == ["lazyveh_ctrl", "plotting"]
            if parts[0] == "matplotlib" or (parts[0] == "lazyveh_ctrl" and len(parts) > 1
                                            and parts[1] in OUTSIDE and not deferred_plot):
                bad.append(f"{path.name} imports {name}")
    return bad


def _imports_of(node, package):
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if node.level == 0:
        return [node.module]
    base = package.split(".")
    base = base[: len(base) - (node.level - 1)]
    return [".".join(base + ([node.module] if node.module else []))]


def test_systems_layer_never_imports_outside_layer():
    # every module below the outside layer, those of subpackages (follow/) too
    checked = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts[0] in OUTSIDE | {"presets"} or parts in {("__init__",), ("__main__",)}:
            continue
        package = ".".join(("lazyveh_ctrl",) + parts[:-1])
        assert outside_layer_imports(path, package) == [], path
        checked.append(".".join(parts))
    assert {"follow.result", "follow.run", "failure", "plant", "core.closedloop"} <= set(checked)


def test_outside_layer_check_allows_only_a_deferred_plot(tmp_path):
    """The check above can fail: only a ``plot`` method may import plotting."""
    (tmp_path / "ok.py").write_text(
        "class R:\n    def plot(self, ax=None):\n"
        "        from .plotting.roads import plot_road_following\n")
    assert outside_layer_imports(tmp_path / "ok.py") == []
    (tmp_path / "bad.py").write_text(
        "from .plotting import base\nimport matplotlib.pyplot\n"
        "def draw():\n    from .report import run\n"
        "class R:\n    def plot(self):\n        import matplotlib\n")
    assert sorted(outside_layer_imports(tmp_path / "bad.py")) == [
        "bad.py imports lazyveh_ctrl.plotting", "bad.py imports lazyveh_ctrl.report",
        "bad.py imports matplotlib", "bad.py imports matplotlib.pyplot"]


def test_import_linter_contracts():
    exe = shutil.which("lint-imports", path=str(pathlib.Path(sys.executable).parent))
    assert exe, "import-linter is part of the test extra"
    cache = PACKAGE.parent / ".import_linter_cache"
    before = {p: p.stat().st_mtime_ns for p in [cache, *cache.rglob("*")] if p.exists()}
    # --no-cache: the suite writes nothing into the source tree.
    proc = subprocess.run([exe, "--no-cache"], cwd=PACKAGE.parent, capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    after = {p: p.stat().st_mtime_ns for p in [cache, *cache.rglob("*")] if p.exists()}
    assert after == before, "lint-imports wrote its cache into the source tree"


#: The systems-layer modules that import python-control when they are imported
#: (every function of theirs builds or runs its systems); docs/design.rst names
#: them. Every other module of the systems layer imports it inside the
#: functions that need it, so the numeric commands never pay for it.
EAGER_CONTROL = {"steering", "laziness", "failure", "follow", "margins", "mpc"}


def _eager_imports(path, package):
    """What a module imports when it is imported: its top-level import statements
    (and those under a top-level ``try``/``if``), not ``if TYPE_CHECKING:`` ones
    nor those inside functions."""
    def walk(body):
        for node in body:
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for base in _imports_of(node, package):
                    yield base
                    if isinstance(node, ast.ImportFrom):  # "from . import steering"
                        yield from (f"{base}.{alias.name}" for alias in node.names)
            elif isinstance(node, ast.If) and "TYPE_CHECKING" not in ast.unparse(node.test):
                yield from walk(node.body + node.orelse)
            elif isinstance(node, ast.Try):
                yield from walk(node.body)
    return set(walk(ast.parse(path.read_text()).body))


def test_python_control_is_imported_where_the_design_says():
    graph = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        package = name if parts[-1] == "__init__" else name.rpartition(".")[0]
        graph[name] = _eager_imports(path, package)

    def eager(name, seen):
        if name in seen:
            return False
        seen.add(name)
        parents = [".".join(name.split(".")[:k]) for k in range(2, name.count(".") + 1)]
        return any(dep.split(".")[0] == "control" or (dep in graph and eager(dep, seen))
                   for dep in graph.get(name, set()) | set(parents))

    top = {name.split(".")[1] for name in graph if name.count(".") >= 1}
    systems = top - OUTSIDE - {"core", "__main__", "presets"}
    found = {m for m in systems if eager(f"lazyveh_ctrl.{m}", set())}
    assert found == EAGER_CONTROL


def literal_time_step_defaults(root):
    """Functions whose ``dt`` defaults to the literal value of ``DT``, not to ``DT``.

    A different step (a bisection's coarser one) is a different default and
    is allowed; the same step written out again is the rule in two places.
    """
    from lazyveh_ctrl.core.conventions import DT

    bad = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            args = node.args
            positional = args.posonlyargs + args.args
            pairs = list(zip(positional[len(positional) - len(args.defaults):],
                             args.defaults, strict=True))
            pairs += [(a, d) for a, d in zip(args.kwonlyargs, args.kw_defaults, strict=True)
                      if d is not None]
            bad += [f"{path.relative_to(root)}:{node.lineno} {node.name}(dt={d.value})"
                    for a, d in pairs
                    if a.arg == "dt" and isinstance(d, ast.Constant)
                    and isinstance(d.value, (int, float)) and d.value == DT]
    return bad


def test_the_default_time_step_is_written_once(tmp_path):
    """Every ``dt=`` default of the package at the default step is ``core.conventions.DT``.

    The check itself is exercised on a file with a literal default, so it
    cannot pass by finding nothing.
    """
    assert literal_time_step_defaults(PACKAGE) == []
    (tmp_path / "m.py").write_text("def f(x, *, dt=0.01):\n    return x\n")
    assert literal_time_step_defaults(tmp_path) == ["m.py:1 f(dt=0.01)"]
