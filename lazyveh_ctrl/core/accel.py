"""The kernel choice: numpy (the reference and the default) or numba (the ``[fast]`` extra).

This module is the one home of the choice of compiled kernel: the allowed
names (:data:`KERNELS`), the default (:data:`DEFAULT_KERNEL`), the check of
a ``kernel=`` argument (:func:`check_kernel`), the one place that imports
numba (:func:`numba_module`) and the error when it is not installed
(:class:`~lazyveh_ctrl.errors.KernelUnavailableError`). Every function that
takes ``kernel=`` calls :func:`check_kernel`; a compiled twin of a numpy
kernel gets numba from :func:`numba_module`.

Importing this module imports neither numba nor a compiled kernel, and
compiles nothing: a process pays for numba (about 0.3 s to import, and the
JIT of each kernel on its first call, or the load from numba's cache) only
when it asks for ``kernel="numba"``. numba's on-disk cache goes to a
per-user folder in the system's temporary directory (:func:`cache_dir`),
never next to the source, unless ``NUMBA_CACHE_DIR`` says otherwise.

Install the extra with ``pip install "lazyveh-ctrl[fast]"``.
"""

from __future__ import annotations

import os

from ..errors import KernelUnavailableError, check_option

__all__ = [
    "DEFAULT_KERNEL",
    "FAST_EXTRA",
    "KERNELS",
    "cache_dir",
    "check_kernel",
    "kernel_label",
    "numba_module",
]

#: The kernels a ``kernel=`` argument accepts: ``"numpy"`` is the reference,
#: ``"numba"`` its compiled twin (the ``[fast]`` extra), which agrees with it
#: to 1e-12 (``tests/test_accel.py``).
KERNELS = ("numpy", "numba")
#: The kernel used unless asked otherwise: accelerators are a choice, not a default.
DEFAULT_KERNEL = "numpy"
#: How a user gets the compiled kernel.
FAST_EXTRA = 'pip install "lazyveh-ctrl[fast]"'


def cache_dir() -> str:
    """The folder of numba's on-disk cache of compiled kernels.

    ``NUMBA_CACHE_DIR`` when it is set, else a per-user folder in the
    system's temporary directory (``tempfile.gettempdir()``), so that no
    compiled file is ever written into the source tree or an installed
    package.

    Returns
    -------
    str
        The folder (it need not exist yet; numba creates it).
    """
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given:
        return given
    import tempfile

    user = os.getuid() if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
    return os.path.join(tempfile.gettempdir(), f"lazyveh-ctrl-numba-{user}")


def numba_module():
    """Import numba for a compiled kernel, with its cache in :func:`cache_dir`.

    Returns
    -------
    module
        The ``numba`` module.

    Raises
    ------
    KernelUnavailableError
        numba is not installed, or cannot be imported here (for example
        built against another numpy); the message says how to install the
        extra and that ``kernel="numpy"`` needs nothing.

    Notes
    -----
    numba reads ``NUMBA_CACHE_DIR`` when it is imported and again before
    each compilation, so the folder is set in the environment (when the
    user has not set it), which worker processes inherit.
    """
    os.environ.setdefault("NUMBA_CACHE_DIR", cache_dir())
    try:
        import numba
    except ImportError as exc:
        raise KernelUnavailableError(
            f"kernel='numba' needs numba, which cannot be imported here ({exc}); "
            f"install the extra with {FAST_EXTRA}, or use kernel='numpy' (the default)",
            argument="kernel") from None
    if not numba.config.CACHE_DIR:  # numba was imported before the folder was set
        numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]
    return numba


def check_kernel(kernel) -> str:
    """Check a ``kernel=`` argument, and that its kernel can run here.

    Parameters
    ----------
    kernel : {"numpy", "numba"}
        The kernel asked for.

    Returns
    -------
    str
        ``kernel``.

    Raises
    ------
    OptionError
        ``kernel`` is not one of :data:`KERNELS`.
    KernelUnavailableError
        ``kernel="numba"`` and numba cannot be imported (an
        :class:`~lazyveh_ctrl.errors.OptionError` too).

    Examples
    --------
    >>> check_kernel("numpy")
    'numpy'
    >>> check_kernel("cuda")
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.errors.OptionError: kernel must be one of 'numpy', 'numba'; got 'cuda'
    """
    check_option("kernel", kernel, KERNELS)
    if kernel == "numba":
        numba_module()
    return kernel


def kernel_label(kernel) -> str:
    """The kernel and the version of the package that runs it, as a benchmark prints it.

    Parameters
    ----------
    kernel : {"numpy", "numba"}
        The kernel.

    Returns
    -------
    str
        For example ``"numba 0.68.1"`` or ``"numpy 2.2.6"``.
    """
    check_kernel(kernel)
    if kernel == "numba":
        return f"numba {numba_module().__version__}"
    import numpy as np

    return f"numpy {np.__version__}"
