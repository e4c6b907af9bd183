"""The package's namespace: every public name and submodule reachable, and stated in the stub."""

import ast
import importlib
import pkgutil
from pathlib import Path

import lazyveh_ctrl

STUB = Path(lazyveh_ctrl.__file__).with_name("__init__.pyi")


def _stub_names():
    """Map each name the stub exports to the module it names (None: a variable)."""
    tree = ast.parse(STUB.read_text())
    names = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            for alias in node.names:
                # the re-export form `import x as x` (PEP 484) is what a type checker exports
                assert alias.asname == alias.name, ast.unparse(node)
                names[alias.name] = node.module or alias.name
        elif isinstance(node, ast.AnnAssign):
            names[node.target.id] = None
        elif isinstance(node, ast.Assign) and node.targets[0].id == "__all__":
            # a literal list, as type checkers read it, equal to the package's
            assert ast.literal_eval(node.value) == lazyveh_ctrl.__all__
            names["__all__"] = None
    return names


def test_stub_states_exactly_the_public_names():
    names = _stub_names()
    assert "__all__" in names and "__version__" in names
    assert set(names) - {"__version__", "__all__"} == set(lazyveh_ctrl.__all__)
    # each name from the module that __getattr__ loads it from
    assert {n: m for n, m in names.items() if n in lazyveh_ctrl._EXPORTS} == \
        lazyveh_ctrl._EXPORTS


def test_every_submodule_is_listed():
    found = {m.name for m in pkgutil.iter_modules(lazyveh_ctrl.__path__)
             if not m.name.startswith("_")}
    assert found == set(lazyveh_ctrl._SUBMODULES)


def test_every_name_and_submodule_resolves(fresh_python):
    # in a fresh interpreter: the names must load from `import lazyveh_ctrl` alone
    # (forked from one that imported python-control and numpy, nothing of the package)
    code = ("import types, lazyveh_ctrl as L\n"
            "bad = [n for n in L.__all__ if getattr(L, n) is None]\n"
            "mods = [n for n in L._SUBMODULES\n"
            "        if not isinstance(getattr(L, n), types.ModuleType)]\n"
            "assert not bad and not mods, (bad, mods)\n"
            "assert L.plant is __import__('lazyveh_ctrl.plant').plant\n"
            "assert L.follow_road.__module__.startswith('lazyveh_ctrl.')\n")
    proc = fresh_python.run(code, preload=("control",))
    assert proc.returncode == 0, proc.stderr
    assert "lazyveh_ctrl.follow" in proc.modules and "lazyveh_ctrl.report" in proc.modules


def test_exported_names_are_their_modules_public_names():
    for name, module in lazyveh_ctrl._EXPORTS.items():
        mod = importlib.import_module(f"lazyveh_ctrl.{module}")
        assert name in mod.__all__, (name, module)
        assert getattr(lazyveh_ctrl, name) is getattr(mod, name)


def test_import_is_cheap_and_unknown_names_raise(fresh_python):
    code = ("import sys, lazyveh_ctrl\n"
            "heavy = {'control', 'matplotlib', 'sympy', 'scipy'} & set(sys.modules)\n"
            "assert not heavy, heavy\n"
            "try:\n"
            "    lazyveh_ctrl.no_such_name\n"
            "except AttributeError as e:\n"
            "    assert 'no_such_name' in str(e)\n"
            "else:\n"
            "    raise AssertionError\n"
            "assert sorted(dir(lazyveh_ctrl)) == sorted(lazyveh_ctrl.__all__)\n")
    proc = fresh_python.run(code)
    assert proc.returncode == 0, proc.stderr
