"""Layout checks of a drawn matplotlib figure, shared by the report tests (not a test module)."""

from __future__ import annotations

import math
import re

import numpy as np

# -- layout checks of a drawn figure ------------------------------------------------------
# A unit in brackets ("[m/s]", "[-]"), or in parentheses made of unit symbols only ("(m/s)").
_UNIT = re.compile(r"\[[^\]]+\]|\((?:\s|\d|[-/^*.]|m|s|rad|deg|N|kg|Hz)+\)")


def _shown(text) -> bool:
    return text.get_visible() and bool(text.get_text().strip())


def _corners(text, renderer) -> np.ndarray:
    """The corners (4 x 2, display pixels) of a text's box, rotated with the text.

    The window extent of a rotated text is the upright box around it, which
    overlaps its neighbours where the text does not; the box has the same
    centre, so the rotated one is the unrotated size turned about it.
    """
    box = text.get_window_extent(renderer)
    angle = math.radians(text.get_rotation())
    if abs(math.sin(angle)) < 1e-9:
        return np.array([[box.x0, box.y0], [box.x1, box.y0], [box.x1, box.y1],
                         [box.x0, box.y1]])
    rotation = text.get_rotation()
    text.set_rotation(0.0)
    flat = text.get_window_extent(renderer)
    text.set_rotation(rotation)
    w, h, c, s = flat.width / 2, flat.height / 2, math.cos(angle), math.sin(angle)
    centre = np.array([(box.x0 + box.x1) / 2, (box.y0 + box.y1) / 2])
    return centre + np.array([[dx * c - dy * s, dx * s + dy * c]
                              for dx, dy in ((-w, -h), (w, -h), (w, h), (-w, h))])


def _upright(box) -> np.ndarray:
    return np.array([[box.x0, box.y0], [box.x1, box.y0], [box.x1, box.y1], [box.x0, box.y1]])


def _intersect(p, q, pad: float = 1.0) -> bool:
    """Whether two convex quadrilaterals overlap by more than ``pad`` pixels (separating axes)."""
    for poly in (p, q):
        for i in range(4):
            edge = poly[(i + 1) % 4] - poly[i]
            normal = np.array([-edge[1], edge[0]]) / max(np.hypot(*edge), 1e-12)
            a, b = p @ normal, q @ normal
            if min(a.max(), b.max()) - max(a.min(), b.min()) <= pad:
                return False
    return True


def _text_boxes(fig, renderer) -> list:
    """(name, corners) of every text drawn: tick labels, axis labels, titles, texts, legends."""
    out = []
    for k, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        name = f"axes {k}"
        for axis in (ax.xaxis, ax.yaxis, getattr(ax, "zaxis", None)):
            if axis is None or not axis.get_visible() or not ax.axison:  # axis("off")
                continue
            lo, hi = sorted(axis.get_view_interval())
            tol = 1e-9 * max(abs(lo), abs(hi), 1e-300)
            # the Tick objects as the draw left them (asking the axis for its labels
            # would place them again, off their 3D positions); only those in view, and
            # only as many as the locators give (the draw keeps the spare ones of an
            # earlier draw with more ticks, undrawn, at the end of the lists)
            drawn = (axis.majorTicks[:len(axis.get_majorticklocs())]
                     + axis.minorTicks[:len(axis.get_minorticklocs())])
            for tick in drawn:
                if lo - tol <= tick.get_loc() <= hi + tol:
                    out += [(f"{name}: tick {t.get_text()!r}", _corners(t, renderer))
                            for t in (tick.label1, tick.label2) if _shown(t)]
            for kind, t in (("label", axis.label), ("offset", axis.get_offset_text())):
                if _shown(t):
                    out.append((f"{name}: {kind} {t.get_text()!r}", _corners(t, renderer)))
        for t in (ax.title, ax._left_title, ax._right_title, *ax.texts):
            if _shown(t):
                out.append((f"{name}: {t.get_text()!r}", _corners(t, renderer)))
        legend = ax.get_legend()
        if legend is not None and legend.get_visible():
            out.append((f"{name}: legend", _upright(legend.get_window_extent(renderer))))
    out += [(f"figure: {t.get_text()!r}", _corners(t, renderer)) for t in fig.texts
            if _shown(t)]
    out += [("figure legend", _upright(leg.get_window_extent(renderer))) for leg in fig.legends]
    return out


def _overlapping_texts(fig, renderer) -> list:
    boxes = _text_boxes(fig, renderer)
    return [(a, b) for i, (a, pa) in enumerate(boxes) for b, pb in boxes[i + 1:]
            if _intersect(pa, pb)]


def _labels_without_units(fig) -> list:
    """Axes with data whose x, y (or z) label names no unit; a shared axis is labelled once."""
    out = []
    for k, ax in enumerate(fig.axes):
        if not (ax.get_visible() and ax.axison
                and (ax.lines or ax.collections or ax.images or ax.patches)):
            continue
        colorbar = getattr(ax, "_colorbar", None)
        if colorbar is not None:  # only its long axis is labelled
            axis = ax.yaxis if colorbar.orientation == "vertical" else ax.xaxis
            if not _UNIT.search(axis.get_label_text()):
                out.append(f"axes {k}: colorbar label {axis.get_label_text()!r}")
            continue
        for which in ("x", "y", "z"):
            axis = getattr(ax, f"{which}axis", None)
            if axis is None:
                continue
            text = axis.get_label_text()
            if not text and which != "z":
                shared = getattr(ax, f"get_shared_{which}_axes")().get_siblings(ax)
                if any(_UNIT.search(getattr(o, f"{which}axis").get_label_text())
                       for o in shared if o is not ax):
                    continue
            if not _UNIT.search(text):
                out.append(f"axes {k}: {which} label {text!r}")
    return out


def _layout_problems(fig, renderer) -> list:
    return [f"{a} overlaps {b}" for a, b in _overlapping_texts(fig, renderer)] + [
        f"no unit: {x}" for x in _labels_without_units(fig)]


