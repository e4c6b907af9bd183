"""Every example runs headless, once per test run (as python-control's run_examples.sh).

The examples run here, in this process (``runpy``, as sphinx-gallery runs
them), each in an empty working directory. The Sphinx builds of
``tests/test_docs.py`` render the gallery without running them again
(``plot_gallery=0``); a docs build by hand runs them for their figures.
"""

import contextlib
import pathlib
import runpy
import socket
import sys
import warnings

import matplotlib.pyplot as plt
import pytest

EXAMPLES = sorted((pathlib.Path(__file__).parent.parent / "examples").glob("*.py"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 3


@contextlib.contextmanager
def _fixed_ports_taken(*ports):
    """Hold ``ports`` (where free) so that an example binding one of them shows it."""
    with contextlib.ExitStack() as stack:
        for port in ports:
            sock = stack.enter_context(socket.socket())
            with contextlib.suppress(OSError):  # already taken: as good
                sock.bind(("127.0.0.1", port))
                sock.listen()
        yield


# An example that asks for a maneuver beyond the linear-tire limit says so and
# catches the warning; one that leaks it is an error.
@pytest.mark.filterwarnings("error::lazyveh_ctrl.errors.LinearTireWarning")
@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, tmp_path, monkeypatch):
    text = path.read_text()
    assert text.startswith('"""'), "gallery item needs a docstring title"
    assert "\n====" in text.split('"""')[1], "gallery title must be underlined"
    monkeypatch.chdir(tmp_path)
    # The Dask example's workers as threads (--threads, which it documents): the same
    # scheduler, tasks and records without starting two worker processes.
    args = ["--threads"] if path.name == "monte_carlo_dask.py" else []
    monkeypatch.setattr(sys, "argv", [str(path), *args])
    plt.close("all")
    # The Dask dashboard's default port 8787 taken: distributed warns "Port 8787 is
    # already in use" unless the example asks for a free port (":0").
    with _fixed_ports_taken(8787), warnings.catch_warnings(record=True) as seen:
        warnings.filterwarnings("always", message="Port 8787")
        names = runpy.run_path(str(path), run_name="__main__")
    for w in seen:  # the others go on to pytest as they came
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    assert not [w for w in seen if "Port 8787" in str(w.message)], "binds port 8787"
    assert plt.get_fignums(), "a gallery example draws at least one figure"
    assert not any(tmp_path.iterdir()), "examples must not write files"
    if path.name == "monte_carlo_dask.py":
        _check_dask_records(names)


def _check_dask_records(names):
    """The records of the Dask example's cluster are the serial sweep's, record for record.

    The suite's one Dask run: the example's chunks, submitted through
    ``Client.get_executor()`` to the LocalCluster's scheduler and its two workers
    (threads here) and gathered back, give what one process computes for them.
    """
    from lazyveh_ctrl import sweep

    res = names["res"]
    assert names["where"] == "dask LocalCluster (threads)"
    assert len(res) == names["n_cars"] > names["chunk_size"]  # more than one task
    serial = sweep("follow", names["car"], spread=names["spread"], n=len(res), seed=res.seed,
                   chunk_size=names["chunk_size"], **names["study"])
    assert res.records == serial.records
