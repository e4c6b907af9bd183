"""Short reprs of result objects: the one rule of how a result shows in a REPL.

A result holds arrays of thousands of samples; its ``repr`` names the key
numbers instead (python-control's ``TimeResponseData`` does the same) and
stays a few hundred characters long, whatever the size of the data. Each
result class states which attributes are its key numbers::

    def __repr__(self):
        return short_repr(self, "vehicle", "max_abs_error", "lag_ls")
"""

from __future__ import annotations

import numpy as np

__all__ = ["MAX_REPR", "brief", "short_repr"]

#: Longest repr of a result [characters]; longer ones end in ``...)``.
MAX_REPR = 300

_MAX_TEXT = 40  # characters of a string shown
_MAX_ITEMS = 4  # items of a sequence or array shown in full


def _scalar(value) -> bool:
    return value is None or isinstance(value, bool | int | float | str | np.generic)


def brief(value) -> str:
    """A value in a few characters.

    Numbers to 4 significant digits; a string cut at 40 characters; an array
    or a sequence of more than 4 items by its shape (and an array's range);
    a dict of up to 8 numbers in full, any other by its keys; an object with
    a ``name`` (a vehicle, a road, a maneuver) by its type and name; any
    other object by its type.

    Examples
    --------
    >>> import numpy as np
    >>> brief(0.123456789), brief(np.linspace(0.0, 2.0, 201)), brief({"r": 1, "a_y": 2})
    ('0.1235', 'array(201, 0..2)', "{'r': 1, 'a_y': 2}")
    """
    if value is None:
        return "None"
    if isinstance(value, bool | np.bool_):
        return repr(bool(value))
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return f"{float(value):.4g}"
    if isinstance(value, str):
        return repr(value if len(value) <= _MAX_TEXT else value[:_MAX_TEXT - 3] + "...")
    if isinstance(value, np.ndarray):
        if value.ndim == 0:  # a 0-d array (a query at one arc length) is its one value
            return brief(value[()])
        if value.size <= _MAX_ITEMS and value.ndim <= 1:
            return "[" + ", ".join(brief(v) for v in value.tolist()) + "]"
        shape = "x".join(str(n) for n in value.shape)
        if value.dtype.kind in "fiu" and value.size:
            finite = value[np.isfinite(value)]
            if finite.size:
                return f"array({shape}, {brief(finite.min())}..{brief(finite.max())})"
        return f"array({shape})"
    if isinstance(value, dict):
        if len(value) <= 2 * _MAX_ITEMS and all(_scalar(v) for v in value.values()):
            return "{" + ", ".join(f"{brief(k)}: {brief(v)}" for k, v in value.items()) + "}"
        keys = list(value)
        shown = ", ".join(brief(k) for k in keys[:_MAX_ITEMS])
        return "{" + shown + (", ..." if len(keys) > _MAX_ITEMS else "") + "}"
    if isinstance(value, list | tuple):
        if len(value) <= _MAX_ITEMS and all(_scalar(v) for v in value):
            inner = ", ".join(brief(v) for v in value)
            if isinstance(value, list):
                return f"[{inner}]"
            return f"({inner},)" if len(value) == 1 else f"({inner})"
        return f"<{len(value)} {type(value).__name__}>"
    name = getattr(value, "name", None)
    if isinstance(name, str):
        return f"{type(value).__name__}({brief(name)})"
    return f"<{type(value).__name__}>"


def short_repr(obj, *names: str, **values) -> str:
    """``Type(name=value, ...)`` of the named attributes, each :func:`brief`.

    Parameters
    ----------
    obj : object
        The result.
    *names : str
        Attributes of ``obj`` to show, in order.
    **values
        Further key numbers that are not attributes (derived ones), shown
        after them.

    Returns
    -------
    str
        At most :data:`MAX_REPR` characters.
    """
    parts = [f"{n}={brief(getattr(obj, n))}" for n in names]
    parts += [f"{n}={brief(v)}" for n, v in values.items()]
    text = f"{type(obj).__name__}({', '.join(parts)})"
    if len(text) > MAX_REPR:
        text = text[:MAX_REPR - 4] + "...)"
    return text
