"""Every example runs headless (as python-control's run_examples.sh does)."""

import os
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = sorted((pathlib.Path(__file__).parent.parent / "examples").glob("*.py"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 3


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert not any(tmp_path.iterdir()), "examples must not write files"
    text = path.read_text()
    assert text.startswith('"""'), "gallery item needs a docstring title"
    assert "\n====" in text.split('"""')[1], "gallery title must be underlined"
