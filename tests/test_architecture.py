"""The layer contract: the core is pure numpy/scipy; imports point one way."""

import ast
import pathlib
import shutil
import subprocess
import sys

PACKAGE = pathlib.Path(__file__).parent.parent / "lazyveh_ctrl"
FORBIDDEN_IN_CORE = {"control", "matplotlib", "sympy"}
OUTSIDE = {"plotting", "cli", "report"}


def _imports(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            yield ("." * node.level) + (node.module or "")


def test_core_is_pure_numpy():
    for path in (PACKAGE / "core").glob("*.py"):
        for name in _imports(path):
            top = name.lstrip(".").split(".")[0]
            assert top not in FORBIDDEN_IN_CORE, f"{path.name} imports {name}"
            if name.startswith(".."):
                assert name.startswith("..errors") or name == "..", (
                    f"core/{path.name} imports the upper layer {name}")


def test_systems_layer_never_imports_outside_layer():
    for path in PACKAGE.glob("*.py"):
        if path.stem in OUTSIDE or path.stem in {"__init__", "__main__"}:
            continue
        for name in _imports(path):
            top = name.lstrip(".").split(".")[0]
            assert top != "matplotlib", f"{path.name} imports matplotlib"
            if name.startswith("."):
                assert top not in OUTSIDE, f"{path.name} imports {name}"


def test_import_linter_contracts():
    exe = shutil.which("lint-imports", path=str(pathlib.Path(sys.executable).parent))
    assert exe, "import-linter is part of the test extra"
    proc = subprocess.run([exe], cwd=PACKAGE.parent, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
