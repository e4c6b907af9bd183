"""The numbers the chapter prints, and how a computed value is compared with them.

They live in one data file, ``lazyveh_ctrl/presets/chapter_printed.toml``
(shipped in the wheel): one entry per row of the reproduction table with the
quantity, the chapter's equation or section, the printed value with its
digits, the unit, the kind of comparison and a note. The report and the
tests read them from here; the library itself holds no expected value.

Examples
--------
>>> p = chapter_printed()["S_a_25"]
>>> p.printed, p.unit, p.kind, p.reference
('136.36', 'm/s^2/rad', 'digits', 'eq. (1.71)')
>>> p.value, p.half_unit
(136.36, 0.005)
>>> agrees("digits", "0.036", 0.03649), agrees("sign", "< 0", -0.1)
(True, True)
"""

from __future__ import annotations

import dataclasses
import functools
from decimal import Decimal, InvalidOperation
from importlib.resources import files

__all__ = ["KINDS", "Printed", "about_tolerance", "agrees", "chapter_printed", "half_unit"]

#: Kinds of comparison of a row (see the data file's header).
KINDS = ("digits", "about", "bound", "sign", "misprint", "info")
_SIGNS = ("> 0", "0", "< 0")
_SIGN_TOL = 1e-9  # |x| at or below this counts as 0 for the "sign" rows
_FIELDS = ("key", "quantity", "reference", "printed", "unit", "kind", "note", "convention")


def _path():
    return files("lazyveh_ctrl") / "presets" / "chapter_printed.toml"


@dataclasses.dataclass(frozen=True)
class Printed:
    """One printed number of the chapter (a row of ``chapter_printed.toml``).

    Attributes
    ----------
    key : str
        Machine name, the key of the table row.
    quantity : str
        What it is, as the table shows it.
    reference : str
        Where the chapter prints it (``'eq. (1.71)'``, ``'Fig. 1.24'``).
    printed : str
        The value as printed, digits kept (``'2.70'``); a sign (``'> 0'``,
        ``'0'``, ``'< 0'``) for kind ``'sign'``; ``''`` when nothing is printed.
    unit : str
        SI unit of the printed and the computed value.
    kind : str
        One of :data:`KINDS`.
    note : str
        Why the computed value differs and under which conventions; may hold
        ``{name}`` fields filled from the row's study.
    """

    key: str
    quantity: str
    reference: str
    printed: str
    unit: str
    kind: str
    note: str = ""

    @property
    def value(self) -> float | None:
        """The printed value as a float; None if it is not a number."""
        return _number(self.printed)

    @property
    def half_unit(self) -> float | None:
        """Half a unit of the last printed digit (the ``'digits'`` tolerance)."""
        return half_unit(self.printed)


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def half_unit(printed: str) -> float | None:
    """Half a unit of the last digit of a printed number; None if not a number.

    Parameters
    ----------
    printed : str
        The number as printed, e.g. ``'2.70'``.

    Returns
    -------
    float or None
        ``0.005`` for ``'2.70'``, ``0.5`` for ``'750'``.
    """
    try:
        exponent = Decimal(printed).as_tuple().exponent
    except InvalidOperation:
        return None
    return 0.5 * 10.0**exponent


def agrees(kind: str, printed: str, computed: float | None) -> bool | None:
    """Whether a computed value agrees with the printed one.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    printed : str
        The printed value (see :class:`Printed`).
    computed : float or None
        The library's value, in the row's unit.

    Returns
    -------
    bool or None
        None when there is nothing to compare (kind ``'info'`` or no computed
        value); False for a ``'misprint'``.
    """
    if computed is None or kind == "info":
        return None
    if kind == "misprint":
        return False
    x, c = float(computed), _number(printed)
    if kind == "digits":
        return abs(x - c) <= half_unit(printed) * (1 + 1e-9)
    if kind == "about":
        return abs(x - c) <= about_tolerance() * abs(c)
    if kind == "bound":
        return x <= c
    if kind == "sign":
        return {"> 0": x > _SIGN_TOL, "< 0": x < -_SIGN_TOL, "0": abs(x) <= _SIGN_TOL}[printed]
    raise KeyError(f"unknown row kind {kind!r}; one of {KINDS}")


@functools.cache
def _data() -> dict:
    from ..errors import LazyVehError, read_toml

    return read_toml(_path(), "printed-values file", LazyVehError)


def about_tolerance() -> float:
    """Relative tolerance of the chapter's "about x" claims (kind ``'about'``)."""
    return float(_data()["about"])


@functools.cache
def chapter_printed() -> dict[str, Printed]:
    """Every printed number of the chapter, by row key, in table order.

    Returns
    -------
    dict of str to Printed
        Read from ``lazyveh_ctrl/presets/chapter_printed.toml``; a row's
        ``convention`` is appended to its note.

    Raises
    ------
    RuntimeError
        If the shipped file is malformed (unknown field or kind, a missing
        printed value, a duplicate key).
    """
    data = _data()
    conventions = data.get("conventions", {})
    out: dict[str, Printed] = {}
    for i, row in enumerate(data["row"]):
        where = f"{_path().name}: row {i} ({row.get('key', '?')})"
        unknown = sorted(set(row) - set(_FIELDS))
        if unknown:
            raise RuntimeError(f"{where}: unknown fields {unknown}")
        kind, printed = row["kind"], row.get("printed", "")
        if kind not in KINDS:
            raise RuntimeError(f"{where}: kind must be one of {KINDS}, got {kind!r}")
        if (kind == "info") != (printed == ""):
            raise RuntimeError(f"{where}: a printed value is given if and only if the kind "
                               f"is not 'info'")
        fits = printed in _SIGNS if kind == "sign" else not printed or _number(printed) is not None
        if not fits:
            raise RuntimeError(f"{where}: printed {printed!r} does not fit kind {kind!r}")
        if row["key"] in out:
            raise RuntimeError(f"{where}: duplicate key")
        note = " ".join(x for x in (row.get("note", ""),
                                    conventions[row["convention"]] if "convention" in row
                                    else "") if x)
        out[row["key"]] = Printed(row["key"], row["quantity"], row["reference"], printed,
                                  row["unit"], kind, note)
    return out
