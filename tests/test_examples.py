"""Every example runs headless, once per test run (as python-control's run_examples.sh).

The examples run here, in this process (``runpy``, as sphinx-gallery runs
them), each in an empty working directory. The Sphinx builds of
``tests/test_docs.py`` render the gallery without running them again
(``plot_gallery=0``); a docs build by hand runs them for their figures.
"""

import pathlib
import runpy
import sys

import matplotlib.pyplot as plt
import pytest

EXAMPLES = sorted((pathlib.Path(__file__).parent.parent / "examples").glob("*.py"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 3


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, tmp_path, monkeypatch):
    text = path.read_text()
    assert text.startswith('"""'), "gallery item needs a docstring title"
    assert "\n====" in text.split('"""')[1], "gallery title must be underlined"
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", [str(path)])
    plt.close("all")
    runpy.run_path(str(path), run_name="__main__")
    assert plt.get_fignums(), "a gallery example draws at least one figure"
    assert not any(tmp_path.iterdir()), "examples must not write files"
