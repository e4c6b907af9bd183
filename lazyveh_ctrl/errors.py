"""Exception and warning classes of lazyveh-ctrl.

Every error raised for bad input subclasses :class:`ValueError`, so that
callers who do not care about the details can catch that one class. The
message names the argument, its unit, the value received and what is allowed.
"""

from __future__ import annotations

import math
import re

__all__ = [
    "CriticalSpeedError",
    "MAX_FILE_BYTES",
    "MAX_TOML_DEPTH",
    "check_numbers",
    "check_memory",
    "check_option",
    "check_positive",
    "check_regular_file",
    "plain",
    "plain_numbers",
    "read_bytes",
    "read_toml",
    "CurvatureDiscontinuityWarning",
    "DivergenceError",
    "InfeasibleICRError",
    "InfeasibleRoadError",
    "InputDivergenceError",
    "KernelUnavailableError",
    "LazyVehError",
    "LazyVehWarning",
    "LinearTireWarning",
    "MAX_BYTES",
    "ManeuverError",
    "NearCriticalSpeedWarning",
    "NoSteadyStateError",
    "NonMinimumPhaseError",
    "OperatingPointError",
    "OptionError",
    "ResultSizeError",
    "RoadDefinitionError",
    "RoadQueryError",
    "SpeedProfileError",
    "SweepDefinitionError",
    "VehicleParameterError",
]


class LazyVehError(ValueError):
    """Base class of all bad-input errors of lazyveh-ctrl.

    Parameters
    ----------
    message : str
        What is wrong; when ``argument`` is given it starts with that name.
    argument : str, optional
        The argument the message is about, as the library names it
        (``"a_y_max"``). A caller that took the value under another name (a
        CLI flag) words the message with its own through :meth:`named`.
    mentions : tuple of str, optional
        Other arguments the message names (a limit that a result failed:
        ``"|a_y| above a_y_max = 0.01 m/s^2"``), each as a whole word;
        :meth:`named` renames them too.

    Examples
    --------
    >>> exc = LazyVehError("a_y_max must be finite and > 0 m/s^2, got 0.0",
    ...                    argument="a_y_max")
    >>> str(exc.named({"a_y_max": "--ay-max"}))
    '--ay-max must be finite and > 0 m/s^2, got 0.0'
    >>> exc = LazyVehError("the ICR needs |a_y| = 4.5 m/s^2, above a_y_max = 0.01 m/s^2",
    ...                    mentions=("a_y_max",))
    >>> str(exc.named({"a_y_max": "--ay-max"}))
    'the ICR needs |a_y| = 4.5 m/s^2, above --ay-max = 0.01 m/s^2'
    """

    def __init__(self, *args, argument: str | None = None, mentions: tuple[str, ...] = ()):
        super().__init__(*args)
        if argument is not None and not str(self).startswith(argument):
            raise TypeError(f"the message of an error about {argument!r} must start with it, "
                            f"got {str(self)!r}")
        missing = [m for m in mentions if not _word(m).search(str(self))]
        if missing:
            raise TypeError(f"the message must name {missing[0]!r} (mentions), "
                            f"got {str(self)!r}")
        self.argument = argument
        self.mentions = tuple(mentions)

    def named(self, names) -> LazyVehError:
        """The same error with its argument and mentions called as ``names`` says.

        Parameters
        ----------
        names : mapping of str to str
            The caller's name of each library argument (``{"v_x": "--vx"}``).

        Returns
        -------
        LazyVehError
            A new error of the same type, or this one if neither its argument
            nor any of its mentions is in ``names``.
        """
        renamed = [m for m in self.mentions if m in names]
        name = names.get(self.argument) if self.argument is not None else None
        if name is None and not renamed:
            return self
        text = str(self)
        if name is not None:
            text = name + text[len(self.argument):]
        for mention in renamed:
            text = _word(mention).sub(lambda _, new=names[mention]: new, text)
        return type(self)(text, argument=self.argument if name is None else name,
                          mentions=tuple(names.get(m, m) for m in self.mentions))


def _word(name: str):
    """A pattern of ``name`` as a whole word of a message (not inside another name)."""
    import re

    return re.compile(rf"(?<![\w-]){re.escape(name)}(?!\w)")


def plain_numbers():
    """The context in which numpy values print as plain numbers (``5.0``, ``nan``).

    numpy 2 shows a scalar as ``np.float64(5.0)``, which means nothing to
    someone who typed 5; its 1.25 scalar repr is the plain number. The CLI
    runs every command in it, and :func:`plain` formats one value so.
    """
    import numpy as np

    return np.printoptions(legacy="1.25")


def plain(value) -> str:
    """``repr(value)`` with numpy values as plain numbers: the one format of a value in a message.

    Examples
    --------
    >>> import numpy as np
    >>> plain(np.float64(5.0)), plain(np.float64("nan")), plain((np.int64(3), "a"))
    ('5.0', 'nan', "(3, 'a')")
    """
    with plain_numbers():
        return repr(value)


class OptionError(LazyVehError):
    """A bad option value (a law, feedback, engine, signal or weight name).

    The message names the option, the value received and the allowed set.
    """


class KernelUnavailableError(OptionError):
    """A compiled kernel was asked for (``kernel="numba"``) and cannot be imported here.

    Raised by :func:`lazyveh_ctrl.core.accel.check_kernel`; the message says
    how to install the ``[fast]`` extra.
    """


#: Largest vehicle, road, profile or maneuver file read [bytes] (16 MiB).
MAX_FILE_BYTES = 1 << 24


#: Deepest nesting of arrays, inline tables and table headers in a TOML file read:
#: the package's own files nest 2 deep; Python's TOML parser runs out of stack
#: (``RecursionError``) at about 450.
MAX_TOML_DEPTH = 64

# What cannot hold a nesting bracket: comments and the four kinds of TOML string
# (multi-line ones first; a closing delimiter may be followed by up to two quotes
# that belong to the string).
_TOML_NOT_BRACKETS = re.compile(
    r'#[^\n]*'                        # a comment
    r'|"""(?:\\.|[^\\])*?""""{0,2}'   # a multi-line basic string
    r"|'''.*?''''{0,2}"               # a multi-line literal string
    r'|"(?:\\.|[^"\\\n])*"'           # a basic string
    r"|'[^'\n]*'",                    # a literal string
    re.DOTALL)


def _a(word: str) -> str:
    return ("an " if word[:1] in "AEIOU" else "a ") + word


def _check_file_info(info, path, what: str, error, kind: str = "TOML") -> None:
    import stat

    if not stat.S_ISREG(info.st_mode):
        raise error(f"{what} {str(path)!r} is not a regular file")
    if info.st_size > MAX_FILE_BYTES:
        raise error(f"{what} {str(path)!r} has {info.st_size:,} bytes, above the limit "
                    f"{MAX_FILE_BYTES:,} of {_a(kind)} file here")


def check_regular_file(path, what: str, error, kind: str = "TOML") -> None:
    """Raise ``error`` unless ``path`` is a regular file of at most :data:`MAX_FILE_BYTES`.

    A FIFO would block a read forever and a device (``/dev/zero``) never
    ends: both are refused before they are opened.

    Parameters
    ----------
    path : path-like
        The file.
    what : str
        What it is, for the message (``"road file"``).
    error : type
        The exception class to raise (a :class:`LazyVehError`).
    kind : str
        The file format, for the message (``"TOML"``, ``"OpenDRIVE"``).
    """
    import os

    try:
        info = os.stat(path)
    except OSError as exc:
        raise error(f"{what} {str(path)!r} cannot be read: {exc.strerror}") from None
    _check_file_info(info, path, what, error, kind)


def read_bytes(path, what: str, error, kind: str = "TOML") -> bytes:
    """The bytes of the regular file ``path``, at most :data:`MAX_FILE_BYTES`.

    The size rule of every file the toolbox reads (:func:`read_toml`, the
    OpenDRIVE reader): a regular file, checked before it is opened and on the
    opened file, and read no further than the limit (a file that grew after
    the check is refused too).

    Parameters
    ----------
    path : path-like
        The file.
    what : str
        What it is, for the message (``"road file"``).
    error : type
        The exception class to raise (a :class:`LazyVehError`).
    kind : str
        The file format, for the message (``"TOML"``, ``"OpenDRIVE"``).
    """
    import os

    check_regular_file(path, what, error, kind)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)
                     | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise error(f"{what} {str(path)!r} cannot be read: {exc.strerror}") from None
    with os.fdopen(fd, "rb") as fh:
        _check_file_info(os.fstat(fd), path, what, error, kind)
        try:
            raw = fh.read(MAX_FILE_BYTES + 1)
        except OSError as exc:
            raise error(f"{what} {str(path)!r} cannot be read: {exc.strerror}") from None
    if len(raw) > MAX_FILE_BYTES:  # it grew after the check
        raise error(f"{what} {str(path)!r} has more than {MAX_FILE_BYTES:,} bytes, the limit "
                    f"of {_a(kind)} file here")
    return raw


def _toml_depth(text: str) -> tuple[int, int]:
    """The deepest nesting of ``[``/``{`` outside strings and comments, and its line."""
    import numpy as np

    bare = _TOML_NOT_BRACKETS.sub(lambda m: "\n" * m.group().count("\n"), text)
    codes = np.frombuffer(bare.encode("utf-8"), dtype=np.uint8)
    step = (np.isin(codes, (ord("["), ord("{"))).astype(np.int64)
            - np.isin(codes, (ord("]"), ord("}"))))
    if not step.size:
        return 0, 1
    level = np.cumsum(step)
    depth = level - np.minimum(np.minimum.accumulate(level), 0)  # a stray closer is no credit
    at = int(np.argmax(depth))
    return int(depth[at]), int(np.count_nonzero(codes[:at] == ord("\n"))) + 1


def read_toml(path, what: str, error) -> dict:
    """The mapping in the TOML file ``path``: every file the toolbox reads is read here.

    The checks, each refused with one ``error`` naming the file: a regular
    file (a FIFO would block forever, ``/dev/zero`` never ends) of at most
    :data:`MAX_FILE_BYTES`, checked on the opened file too (so a file swapped
    after the check is not read); UTF-8 text; valid TOML; nested at most
    :data:`MAX_TOML_DEPTH` deep (deeper, Python's parser overflows its stack).

    Parameters
    ----------
    path : path-like
        The file.
    what : str
        What it is, for the message (``"road file"``).
    error : type
        The exception class to raise (a :class:`LazyVehError`).

    Returns
    -------
    dict
        What :func:`tomllib.loads` returns.

    Examples
    --------
    >>> read_toml("/dev/zero", "speed profile file", LazyVehError)
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.errors.LazyVehError: speed profile file '/dev/zero' is not a regular file
    """
    import tomllib

    raw = read_bytes(path, what, error)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{what} {str(path)!r} is not UTF-8 text (byte {exc.start}); TOML files "
                    "are UTF-8") from None
    depth, line = _toml_depth(text)
    if depth > MAX_TOML_DEPTH:
        raise error(f"{what} {str(path)!r} nests arrays or tables {depth} deep (line {line}), "
                    f"above the limit {MAX_TOML_DEPTH}")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{what} {str(path)!r} is not valid TOML: {exc}") from None


def check_positive(name: str, value, unit: str, error: type | None = None) -> float:
    """A finite number > 0 as a float, or ``error`` naming the argument, unit and value.

    Parameters
    ----------
    name : str
        The argument, as the user writes it (``"dt"``, ``"a_y_max"``).
    value : object
        What was given; strings and bools are refused as numbers.
    unit : str
        Its SI unit.
    error : type, optional
        The exception class (a :class:`LazyVehError`); default
        :class:`OperatingPointError`.

    Examples
    --------
    >>> check_positive("dt", 0.01, "s")
    0.01
    """
    error = OperatingPointError if error is None else error
    if isinstance(value, bool | str | bytes):
        raise error(f"{name} must be a number in {unit}, got {value!r}",
                    argument=name)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise error(f"{name} must be a number in {unit}, got {value!r}",
                    argument=name) from None
    if not (math.isfinite(v) and v > 0):
        raise error(f"{name} must be finite and > 0 {unit}, got {v!r}", argument=name)
    return v


def check_numbers(name: str, values, unit: str, error: type | None = None):
    """``values`` as a float array, or ``error`` unless every element is a plain number.

    Strings (``"0"``), booleans (``true`` read as 1) and ragged or nested
    objects are refused, as :func:`check_positive` refuses them for one
    number; the shape and the range are the caller's to check.

    Parameters
    ----------
    name : str
        The argument, as the user writes it (``"v_x"``).
    values : array_like
        What was given.
    unit : str
        Its SI unit.
    error : type, optional
        The exception class (a :class:`LazyVehError`); default
        :class:`OperatingPointError`.

    Returns
    -------
    ndarray
        ``values`` as floats.

    Examples
    --------
    >>> check_numbers("s", [0, 800.0], "m").tolist()
    [0.0, 800.0]
    >>> check_numbers("v_x", [True, True], "m/s")
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.errors.OperatingPointError: v_x must be numbers in m/s, got [True, True]
    """
    import numbers

    import numpy as np

    error = OperatingPointError if error is None else error

    def refuse():
        text = repr(values)
        text = text if len(text) <= 200 else text[:200] + "..."
        return error(f"{name} must be numbers in {unit}, got {text}", argument=name)

    if isinstance(values, np.ndarray):
        if values.dtype.kind not in "iuf":
            raise refuse()
        return values.astype(float)
    if isinstance(values, str | bytes | bool):
        raise refuse()
    try:
        items = np.asarray(values, dtype=object)
    except (TypeError, ValueError):
        raise refuse() from None
    if not all(isinstance(x, numbers.Real) and not isinstance(x, bool | np.bool_)
               for x in items.flat):
        raise refuse()
    return items.astype(float)


def check_option(name: str, value, allowed) -> None:
    """Raise :class:`OptionError` unless ``value`` is one of ``allowed``.

    Parameters
    ----------
    name : str
        The option, as the user writes it (``"law"``, ``"engine"``).
    value : object
        The value received.
    allowed : iterable
        The allowed values.

    Examples
    --------
    >>> check_option("engine", "fast", ("fast", "control"))
    >>> check_option("engine", "slow", ("fast", "control"))
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.errors.OptionError: engine must be one of 'fast', 'control'; got 'slow'
    """
    allowed = tuple(allowed)
    try:
        ok = value in allowed
    except TypeError:  # an unhashable or incomparable value is not an option
        ok = False
    if not ok:
        raise OptionError(f"{name} must be one of {', '.join(map(repr, allowed))}; "
                          f"got {value!r}")


class VehicleParameterError(LazyVehError):
    """A vehicle parameter is missing, of the wrong type, non-finite or <= 0."""


class OperatingPointError(LazyVehError):
    """An operating point (speed v_x, steer delta) is non-finite or out of range."""


class CriticalSpeedError(OperatingPointError):
    """A steady state was asked for at or above the critical speed."""


class ManeuverError(LazyVehError):
    """A maneuver definition is invalid (time grid, speeds, values)."""


class NoSteadyStateError(OperatingPointError):
    """No steady state exists at the operating point: it lies beyond the tires' limit.

    The message names the speed, the steer or lateral acceleration asked for
    and the limit (the largest steady-state lateral acceleration, or the
    largest steer with a steady state).
    """


class InfeasibleICRError(LazyVehError):
    """No (v_x, delta) in the allowed set gives the wanted steady-state ICR."""


class RoadDefinitionError(LazyVehError):
    """A road definition (file or constructor) is invalid."""


class RoadQueryError(LazyVehError):
    """A road query (``Road.evaluate``, ``Road.project`` ...) got a bad argument.

    Not real numbers, not finite or beyond ``roads.MAX_QUERY``; the message
    names the argument.
    """


class InfeasibleRoadError(LazyVehError):
    """A road cannot be followed at the given speed within the limits."""


class NonMinimumPhaseError(LazyVehError):
    """A model inversion was asked for where the inverted system is unstable."""


class DivergenceError(ArithmeticError):
    """A simulation's states passed the divergence bound: a result, not a bad input.

    An oversteer car above its critical speed (or within 2 % below it) is
    unstable, and a run of it without feedback grows until ``|v_y|`` or
    ``|r|`` passes :data:`lazyveh_ctrl.core.integrate.DIVERGENCE_BOUND`: the
    inputs were valid and this is the answer, so the error is not a
    :class:`LazyVehError` (not a :class:`ValueError`): ``except
    LazyVehError`` does not take an unstable car's divergence for bad input.
    It is an :class:`ArithmeticError`, Python's base of the results that
    leave their range (:class:`OverflowError`). The CLI prints it as the
    run's result ("diverged at t = 3.2 s") and exits 3.

    A stable car driven past the bound by its inputs (a 1000-rad steer, a
    1 mm radius) raises the subclass :class:`InputDivergenceError`, which
    is a bad input too. ``except DivergenceError`` takes both; the cause is
    :func:`lazyveh_ctrl.plant.divergence_cause`.

    Attributes
    ----------
    label : str
        The trace (``"vehicle: maneuver"``).
    time : float
        The first output time at which a state was past the bound [s].
    states : tuple of float
        ``(v_y, r)`` there [m/s, rad/s].
    signal : str
        The state that passed it, ``'v_y'`` or ``'r'`` (the larger).
    bound : float
        The bound it passed, in the signal's unit (m/s or rad/s).
    unit : str
        That unit.
    cause : str
        Why it grew, if the raiser knew the car; else ``''``.
    """

    label: str = ""
    time: float = float("nan")
    states: tuple = (float("nan"), float("nan"))
    signal: str = ""
    bound: float = float("nan")
    unit: str = ""
    cause: str = ""


class InputDivergenceError(LazyVehError, DivergenceError):
    """A stable car's run passed the divergence bound: its inputs are beyond the model's range.

    Below its critical speed a car cannot diverge by itself; a steer of
    1000 rad, a 1 mm radius or a huge initial state drove it there. Both a
    :class:`DivergenceError` (the run passed the bound) and a bad input
    (:class:`LazyVehError`, a :class:`ValueError`): the CLI prints it as one
    line on stderr and exits 2.
    """


class ResultSizeError(LazyVehError):
    """A result would be larger than the memory limit (``max_bytes``, :data:`MAX_BYTES`)."""


#: Default memory limit of the arrays one call allocates [bytes] (1 GiB): the one memory
#: rule, :func:`check_memory`.
MAX_BYTES = 2**30


def check_memory(what: str, n_bytes: float, detail: str, *, max_bytes: int | None = None,
                 argument: str | None = None, hint: str = "", mentions: tuple[str, ...] = ()
                 ) -> None:
    """Raise :class:`ResultSizeError` if ``what`` would take more than the memory limit.

    The one memory rule: every function that allocates arrays sized by its
    input (a time grid, road samples, a batch of results) estimates their
    size first and calls this, before it allocates anything.

    Parameters
    ----------
    what : str
        What would be allocated, for the message ("the result", "the time grid").
    n_bytes : float
        The estimated size [bytes].
    detail : str
        How the size comes about ("10000 traces x 3501 samples x 19 signals").
    max_bytes : int, optional
        The limit [bytes]; default :data:`MAX_BYTES`.
    argument : str, optional
        The argument that set the limit (``"max_bytes"``), named in the
        message; default the package's limit, ``errors.MAX_BYTES``.
    hint : str
        What the caller can do instead, appended to the message.
    mentions : tuple of str
        Arguments that ``detail`` or ``hint`` name (``"dt"``), for
        :meth:`LazyVehError.named`.

    Examples
    --------
    >>> check_memory("the grid", 8e6, "1e6 samples x 8 B")
    >>> check_memory("the grid", 8e12, "1e12 samples x 8 B")
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.errors.ResultSizeError: the grid would hold 7.45e+03 GiB (1e12 samples x 8 B),
    above the memory limit errors.MAX_BYTES = 1 GiB
    """
    limit = MAX_BYTES if max_bytes is None else max_bytes
    if n_bytes <= limit:
        return
    name = f"{argument} =" if argument is not None else "the memory limit errors.MAX_BYTES ="
    raise ResultSizeError(f"{what} would hold {n_bytes / 2**30:.3g} GiB ({detail}), above "
                          f"{name} {limit / 2**30:.3g} GiB" + (f"; {hint}" if hint else ""),
                          mentions=mentions)


class SpeedProfileError(LazyVehError):
    """A speed profile that cannot be used: bad knots, limits, or too short a profile."""


class SweepDefinitionError(LazyVehError):
    """A sweep definition is invalid (study, field, grid, spread, n, chunk size)."""


class LazyVehWarning(UserWarning):
    """Base class of all warnings of lazyveh-ctrl."""


class NearCriticalSpeedWarning(LazyVehWarning):
    """The speed is within 2 % of the critical speed."""


class LinearTireWarning(LazyVehWarning):
    """Steer or lateral acceleration beyond the linear-tire range (0.5 g)."""


class CurvatureDiscontinuityWarning(LazyVehWarning):
    """A road has a curvature jump at a join between segments."""
