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
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                yield node.module
                continue
            base = package.split(".")
            base = base[: len(base) - (node.level - 1)]
            yield ".".join(base + ([node.module] if node.module else []))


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


def test_systems_layer_never_imports_outside_layer():
    for path in PACKAGE.glob("*.py"):
        if path.stem in OUTSIDE or path.stem in {"__init__", "__main__"}:
            continue
        for name in _imports(path, "lazyveh_ctrl"):
            assert name.split(".")[0] != "matplotlib", f"{path.name} imports matplotlib"
            parts = name.split(".")
            assert not (parts[0] == "lazyveh_ctrl" and len(parts) > 1
                        and parts[1] in OUTSIDE), f"{path.name} imports {name}"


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
