"""The kernel choice (core/accel.py): numpy the default, numba the optional compiled twin."""

import os
import pathlib
import sys

import pytest

from lazyveh_ctrl.core import accel
from lazyveh_ctrl.errors import KernelUnavailableError, LazyVehError, OptionError

PACKAGE = pathlib.Path(__file__).parent.parent / "lazyveh_ctrl"


def test_kernel_choice_and_its_errors():
    assert accel.DEFAULT_KERNEL == "numpy" == accel.KERNELS[0]
    assert accel.check_kernel("numpy") == "numpy"
    assert accel.check_kernel("numba") == "numba"  # the [fast] extra is in the test extra
    for bad in ("cuda", "NUMBA", None, ["numba"]):
        with pytest.raises(OptionError, match=r"^kernel must be one of 'numpy', 'numba'; got "):
            accel.check_kernel(bad)


def test_numba_not_installed_is_one_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "numba", None)  # `import numba` raises ImportError
    with pytest.raises(KernelUnavailableError) as info:
        accel.check_kernel("numba")
    exc = info.value
    assert isinstance(exc, OptionError) and isinstance(exc, LazyVehError)
    assert exc.argument == "kernel"
    assert str(exc).startswith("kernel='numba' needs numba, which cannot be imported here (")
    assert 'pip install "lazyveh-ctrl[fast]"' in str(exc) and "kernel='numpy'" in str(exc)
    assert str(exc.named({"kernel": "--kernel"})).startswith("--kernel='numba' needs numba")
    assert accel.check_kernel("numpy") == "numpy"  # the reference needs nothing


def test_numba_cache_is_never_in_the_source_tree(monkeypatch, tmp_path):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    default = pathlib.Path(accel.cache_dir()).resolve()
    assert not default.is_relative_to(PACKAGE.parent.resolve())
    import tempfile

    assert default.parent == pathlib.Path(tempfile.gettempdir()).resolve()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert accel.cache_dir() == str(tmp_path)
    numba = accel.numba_module()
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path)
    assert accel.kernel_label("numba") == f"numba {numba.__version__}"
    assert accel.kernel_label("numpy").startswith("numpy ")
