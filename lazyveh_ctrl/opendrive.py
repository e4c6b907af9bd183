r"""OpenDRIVE (``.xodr``) roads in and out: the plan view of one road, one lane.

OpenDRIVE's plan view is made of the toolbox's own pieces: ``line``, ``arc``
and ``spiral`` (a clothoid, eqs. 1.80-1.84) are read exactly, as a
:class:`~lazyveh_ctrl.roads.Line`, :class:`~lazyveh_ctrl.roads.Arc` or
:class:`~lazyveh_ctrl.roads.Clothoid` with the file's length and curvatures.
``paramPoly3`` (``pRange`` ``arcLength`` or ``normalized``) and the deprecated
``poly3`` are chains of clothoids whose curvature matches the polynomial's
exact curvature :math:`(u'v'' - v'u'')/(u'^2 + v'^2)^{3/2}` at their nodes,
refined until the chain lies within :data:`APPROXIMATION_TOLERANCE` of the
polynomial (a lane's offset curve: :data:`LANE_TOLERANCE`); the error
measured on every piece is returned (:attr:`Imported.max_error`).

A lane's centre line lies at the offset :math:`d(s)` (left positive) from the
reference line: the ``laneOffset`` plus the widths of the lanes between, plus
half the lane's own width; a lane given by its outer ``<border>`` (its ``t``
from the reference line) lies halfway between the edge inside it and that
border (ASAM: a lane with both takes its widths). For a constant offset its curvature is

.. math:: \kappa_{lane} = \frac{\kappa}{1 - d\,\kappa}

(exact for lines and arcs: an arc of length :math:`L (1 - d\kappa)`), and in
general, with :math:`a = 1 - d\kappa`, :math:`b = d'`,
:math:`\kappa_{lane} = (a^2\kappa + a d'' + b (d'\kappa + d\kappa') + b^2\kappa)
/ (a^2 + b^2)^{3/2}`; an offset at or beyond the radius (:math:`d\kappa \ge 1`)
is refused. The imported road runs in the reference line's direction and its
arc length is the lane's own (the file's ``s`` of each piece is in
:attr:`Imported.pieces`).

The ``<lateralProfile>``'s ``<superelevation>`` records become the road roll
(:class:`~lazyveh_ctrl.roads.Bank`, OpenDRIVE's sign: positive falls to the
right) in the imported road's own arc length, and :func:`write` writes them
back; ``<crossfall>`` and a ``<shape>`` that is not flat are refused.

The XML is parsed by :mod:`xml.parsers.expat` with every DTD refused (no
entity can be declared, so none expands: the "billion laughs" attack), from
at most :data:`~lazyveh_ctrl.errors.MAX_FILE_BYTES` read by
:func:`~lazyveh_ctrl.errors.read_bytes`, the rule of every file read.

Examples
--------
>>> import tempfile, pathlib
>>> from lazyveh_ctrl import roads
>>> road = roads.chapter_road_1()
>>> path = pathlib.Path(tempfile.mkdtemp()) / "road1.xodr"
>>> _ = road.to_opendrive(path, lane_width=3.5)
>>> back = roads.from_opendrive(path)
>>> back.segments == road.segments and back.start == road.start
True
"""

from __future__ import annotations

import bisect
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import NamedTuple
from xml.parsers import expat

import numpy as np

from .core import geometry
from .errors import RoadDefinitionError, check_positive, plain, read_bytes
from .roads import LENGTH_RANGE, Arc, Bank, Clothoid, Line, Road, Start

__all__ = [
    "APPROXIMATION_TOLERANCE",
    "GAP_TOLERANCE",
    "KINK_TOLERANCE",
    "LANE_TOLERANCE",
    "GEOMETRY_TYPES",
    "Imported",
    "Piece",
    "read",
    "write",
]

#: Largest position gap [m] between the end of a plan-view piece and the start of
#: the next (and between its end ``s`` and the next one's ``s``) that is read as a join.
GAP_TOLERANCE = 1e-4
#: Largest heading kink [rad] at a plan-view join that is read as a join.
KINK_TOLERANCE = 1e-5
#: Aim of the clothoid chains of the reference line's polynomials [m]: each chain is
#: refined (subdivisions doubled) until it lies within this of the exact curve.
APPROXIMATION_TOLERANCE = 1e-7
#: Aim of the clothoid chains of a lane's centre line where it is no line or arc [m]
#: (an offset clothoid's curvature is not linear: about 1 m pieces on the chapter roads).
LANE_TOLERANCE = 1e-6
#: Most clothoids in the chain of one piece.
MAX_SUBDIVISIONS = 4096
#: The plan-view geometries read (``poly3`` is deprecated in OpenDRIVE 1.6).
GEOMETRY_TYPES = ("line", "arc", "spiral", "paramPoly3", "poly3")

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_FILE = "OpenDRIVE file"


class Piece(NamedTuple):
    """One interval of the file's plan view as imported.

    ``segments[first:first + count]`` of the imported road hold it.
    """

    geometry: int  #: index of the plan-view ``<geometry>`` (counted from 0)
    kind: str  #: its OpenDRIVE type: line, arc, spiral, paramPoly3, poly3
    s: float  #: the file's reference-line ``s`` where the piece starts [m]
    s_end: float  #: ... and ends [m]
    first: int  #: index of its first segment in the imported road
    count: int  #: how many segments hold it
    exact: bool  #: the segments are the file's piece itself (no approximation)
    error: float  #: largest distance measured between the road and the exact curve [m]


class Imported(NamedTuple):
    """What :func:`read` returns: the road and where each of its segments comes from."""

    road: Road  #: the imported road (the lane's centre line, its own arc length)
    road_id: str  #: the OpenDRIVE road ``id``
    lane_id: int | None  #: the lane (``None``: the reference line)
    pieces: tuple[Piece, ...]  #: one per interval, in order
    max_error: float  #: largest distance to the exact curve measured on every piece [m]

    def piece_of_segment(self, index: int) -> Piece:
        """The :class:`Piece` that holds ``road.segments[index]``."""
        for p in self.pieces:
            if p.first <= index < p.first + p.count:
                return p
        raise IndexError(index)


# -- parsing ----------------------------------------------------------------------
class _Refused(Exception):
    pass


def _parse(path) -> ET.Element:
    """The root element of an OpenDRIVE file, parsed with every DTD refused."""
    raw = read_bytes(path, _FILE, RoadDefinitionError, "OpenDRIVE")
    parser = expat.ParserCreate()
    builder = ET.TreeBuilder()

    def refuse(what):
        def handler(*args):
            raise _Refused(f"{_FILE} {str(path)!r} declares {what} (line "
                           f"{parser.CurrentLineNumber}): refused; an OpenDRIVE file needs no "
                           "DTD, and a DTD's entities can expand without bound")
        return handler

    parser.StartDoctypeDeclHandler = refuse("a DTD (<!DOCTYPE>)")
    parser.EntityDeclHandler = refuse("an entity (<!ENTITY>)")
    parser.UnparsedEntityDeclHandler = refuse("an entity (<!ENTITY>)")
    parser.ExternalEntityRefHandler = refuse("an external entity")
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    parser.StartElementHandler = builder.start
    parser.EndElementHandler = builder.end
    parser.CharacterDataHandler = builder.data
    try:
        parser.Parse(raw, True)
    except _Refused as exc:
        raise RoadDefinitionError(str(exc)) from None
    except expat.ExpatError as exc:
        raise RoadDefinitionError(
            f"{_FILE} {str(path)!r} is not XML: {expat.ErrorString(exc.code)} (line "
            f"{exc.lineno}, column {exc.offset})") from None
    root = builder.close()
    if root.tag.rpartition("}")[2].rpartition(":")[2] != "OpenDRIVE":
        raise RoadDefinitionError(f"{_FILE} {str(path)!r} is not OpenDRIVE: its root element "
                                  f"is <{root.tag}>, expected <OpenDRIVE>")
    return root


def _num(el, attr: str, unit: str, where: str, default=None) -> float:
    raw = el.get(attr)
    if raw is None:
        if default is not None:
            return default
        raise RoadDefinitionError(f"{where}: <{el.tag}> misses the attribute {attr} [{unit}]")
    try:
        v = float(raw)
    except ValueError:
        v = math.nan
    if not math.isfinite(v):
        raise RoadDefinitionError(f"{where}: <{el.tag}> attribute {attr} must be a finite "
                                  f"number [{unit}], got {raw!r}")
    return v


class _Geometry:
    """One plan-view piece: pose, curvature and its rate at a parameter ``t``."""

    def __init__(self, index, el, where):
        self.index = index
        self.s = _num(el, "s", "m", where)
        self.x = _num(el, "x", "m", where)
        self.y = _num(el, "y", "m", where)
        self.hdg = _num(el, "hdg", "rad", where)
        self.length = _num(el, "length", "m", where)
        if not self.length > 0:
            raise RoadDefinitionError(f"{where}: <geometry> attribute length must be > 0 m, got "
                                      f"{el.get('length')!r}")
        kids = [k for k in el if isinstance(k.tag, str)]
        if len(kids) != 1 or kids[0].tag not in GEOMETRY_TYPES:
            got = ", ".join(f"<{k.tag}>" for k in kids) or "nothing"
            raise RoadDefinitionError(
                f"{where}: unsupported geometry {got} at s = {self.s:g} m; a <geometry> holds "
                f"one of {', '.join(f'<{t}>' for t in GEOMETRY_TYPES)}")
        g = kids[0]
        self.kind = g.tag
        self.where = f"{where} <{g.tag}>"
        if self.kind == "line":
            self.k0 = self.rate = 0.0
        elif self.kind == "arc":
            self.k0, self.rate = _num(g, "curvature", "1/m", where), 0.0
        elif self.kind == "spiral":
            self.k0 = _num(g, "curvStart", "1/m", where)
            self.k1 = _num(g, "curvEnd", "1/m", where)
            self.rate = (self.k1 - self.k0) / self.length
        else:
            self._poly(g, where)
        if self.kind in ("line", "arc", "spiral"):
            self.t_end = self.length
            self.arc_length = self.length

    def _poly(self, g, where):
        if self.kind == "poly3":
            cv = [_num(g, k, "m^(1-n)", where) for k in "abcd"]
            self.cu = np.array([0.0, 1.0, 0.0, 0.0])
            self.cv = np.array(cv)
            # u runs to where the arc length reaches the piece's length
            self.t_end = self.length
            self.t_end = float(self._t_of_arc(np.array(self.length), self.length)[()])
        else:
            self.cu = np.array([_num(g, k + "U", "m", where, 0.0) for k in "abcd"])
            self.cv = np.array([_num(g, k + "V", "m", where, 0.0) for k in "abcd"])
            p_range = g.get("pRange", "arcLength")
            if p_range not in ("arcLength", "normalized"):
                raise RoadDefinitionError(f"{where}: <paramPoly3> attribute pRange must be "
                                          f"arcLength or normalized, got {p_range!r}")
            self.t_end = self.length if p_range == "arcLength" else 1.0
        self.arc_length = float(self._arc(np.array(self.t_end))[()])

    # polynomial helpers ------------------------------------------------------------
    def _uv(self, t, order):
        t = np.asarray(t, dtype=float)
        out = []
        for c in (self.cu, self.cv):
            d = np.polynomial.polynomial.polyder(c, order) if order else c
            out.append(np.polynomial.polynomial.polyval(t, d))
        return out

    def _arc(self, t):
        """Arc length of a polynomial from 0 to ``t`` (8-point Gauss-Legendre, 16 panels)."""
        t = np.asarray(t, dtype=float)
        panels = 16
        h = t / panels
        nodes = (np.arange(panels)[:, None] + 0.5 * (_GL_X[None, :] + 1.0)).ravel()
        tt = t[..., None] * nodes / panels
        du, dv = self._uv(tt, 1)
        return 0.5 * h * (np.hypot(du, dv) @ np.tile(_GL_W, panels))

    def _t_of_arc(self, arc, total):
        t = np.asarray(arc, dtype=float) * (self.t_end / total)
        for _ in range(30):
            du, dv = self._uv(t, 1)
            step = (self._arc(t) - arc) / np.hypot(du, dv)
            t = t - step
            if np.all(np.abs(step) <= 1e-15 * max(1.0, self.t_end)):
                break
        return t

    # the common interface ----------------------------------------------------------
    def t_of_s(self, s):
        """Parameter of the file's ``s`` (polynomials: their arc length scaled to length)."""
        u = np.asarray(s, dtype=float) - self.s
        if self.kind in ("line", "arc", "spiral"):
            return u
        return self._t_of_arc(u * (self.arc_length / self.length), self.arc_length)

    def s_of_t(self, t):
        """The file's ``s`` at parameter ``t``."""
        if self.kind in ("line", "arc", "spiral"):
            return self.s + np.asarray(t, dtype=float)
        return self.s + self._arc(t) * (self.length / self.arc_length)

    def eval(self, t):
        """``x, y, theta, kappa, dkappa/ds, ds/dt`` at parameters ``t``."""
        t = np.asarray(t, dtype=float)
        if self.kind in ("line", "arc", "spiral"):
            th0, k0, c = (np.full(t.shape, v) for v in (self.hdg, self.k0, self.rate))
            dx, dy = geometry.piece_delta(th0, k0, c, np.full(t.shape, self.length), t)
            th = self.hdg + t * (self.k0 + 0.5 * self.rate * t)
            one = np.ones(t.shape)
            return (self.x + dx, self.y + dy, th, self.k0 + self.rate * t,
                    self.rate * one, one)
        u, v = self._uv(t, 0)
        du, dv = self._uv(t, 1)
        ddu, ddv = self._uv(t, 2)
        d3u, d3v = self._uv(t, 3)
        w = np.hypot(du, dv)
        cross = du * ddv - dv * ddu
        with np.errstate(divide="raise", invalid="raise"):  # a cusp: no tangent
            k = cross / w**3
            dw = (du * ddu + dv * ddv) / w
            dk_dt = ((du * d3v - dv * d3u) * w - 3.0 * cross * dw) / w**4
        ch, sh = math.cos(self.hdg), math.sin(self.hdg)
        return (self.x + ch * u - sh * v, self.y + sh * u + ch * v,
                self.hdg + np.arctan2(dv, du), k, dk_dt / w, w)


class _Poly(NamedTuple):
    s: float
    c: tuple[float, float, float, float]


def _polys(elements, what, where, base=0.0, s_attr="s") -> list[_Poly]:
    out = []
    for el in elements:
        s = base + _num(el, s_attr, "m", where)
        out.append(_Poly(s, tuple(_num(el, k, "m", where) for k in "abcd")))
    out.sort(key=lambda p: p.s)
    return out


def _poly_eval(polys, s, nd=3):
    """Value and first two derivatives of a piecewise cubic (zero before its first entry)."""
    s = np.asarray(s, dtype=float)
    out = [np.zeros(s.shape) for _ in range(nd)]
    if not polys:
        return out
    starts = np.array([p.s for p in polys])
    idx = np.searchsorted(starts, s, side="right") - 1
    for j in np.unique(idx[idx >= 0]):  # only the entries the points fall in
        p = polys[j]
        m = idx == j
        u = s[m] - p.s
        a, b, c, d = p.c
        out[0][m] = a + u * (b + u * (c + u * d))
        out[1][m] = b + u * (2 * c + 3 * d * u)
        out[2][m] = 2 * c + 6 * d * u
    return out


class _Lanes:
    """The offset d(s) of a lane's centre from the reference line and its s-derivatives."""

    def __init__(self, road_el, lane_id, where, s_lo, s_hi):
        lanes = road_el.find("lanes")
        self.lane_id = lane_id
        self.breaks = []
        if lanes is None:
            if lane_id not in (None, 0):
                raise RoadDefinitionError(f"{where}: lane_id {lane_id} is not in the road: it "
                                          "has no <lanes>", mentions=("lane_id",))
            self.offset, self.sections = [], []
            return
        self.offset = _polys(lanes.findall("laneOffset"), "laneOffset", where)
        self.breaks += [p.s for p in self.offset]
        self.sections = []
        sections = sorted(lanes.findall("laneSection"), key=lambda e: _num(e, "s", "m", where))
        for i, sec in enumerate(sections):
            s0 = _num(sec, "s", "m", where)
            s1 = (_num(sections[i + 1], "s", "m", where) if i + 1 < len(sections)
                  else math.inf)
            self.breaks.append(s0)
            if lane_id in (None, 0) or s1 <= s_lo or s0 >= s_hi:
                self.sections.append((s0, {}))
                continue
            side = "left" if lane_id > 0 else "right"
            found = {}
            for lane in sec.iterfind(f"{side}/lane"):
                lid = lane.get("id")
                try:
                    lid = int(lid)
                except (TypeError, ValueError):
                    raise RoadDefinitionError(f"{where}: <laneSection s={s0:g}> <lane> attribute "
                                              f"id must be an integer, got {lid!r}") from None
                # ASAM: a lane with <width> and <border> takes the widths
                kind = "width" if lane.find("width") is not None or lane.find(
                    "border") is None else "border"
                polys = _polys(lane.findall(kind), kind, where, s0, "sOffset")
                found[abs(lid)] = (kind, polys)
                self.breaks += [p.s for p in polys]
            need = range(1, abs(lane_id) + 1)
            if any(n not in found for n in need):
                ids = sorted((n if lane_id > 0 else -n) for n in found)
                raise RoadDefinitionError(
                    f"{where}: lane_id must be a lane of every <laneSection> in the range, got "
                    f"{lane_id}; the section at s = {s0:g} m has the {side} lanes {ids}",
                    mentions=("lane_id",))
            self.sections.append((s0, {n: found[n] for n in need}))

    def eval(self, s):
        """``d, d', d''`` at the file's ``s`` [m, -, 1/m]."""
        s = np.asarray(s, dtype=float)
        if self.lane_id is None:
            z = np.zeros(s.shape)
            return z, z, z.copy()
        d = _poly_eval(self.offset, s)
        if self.lane_id == 0 or not self.sections:
            return tuple(d)
        sign = 1.0 if self.lane_id > 0 else -1.0
        starts = np.array([sec[0] for sec in self.sections])
        idx = np.searchsorted(starts, s, side="right") - 1
        for j in np.unique(idx[idx >= 0]):
            lanes = self.sections[j][1]
            m = idx == j
            if not lanes:
                continue
            n = abs(self.lane_id)
            if all(kind == "width" for kind, _ in lanes.values()):
                for lane, (_, polys) in lanes.items():
                    share = 0.5 if lane == n else 1.0
                    w = _poly_eval(polys, s[m])
                    for q in range(3):
                        d[q][m] += sign * share * w[q]
                continue
            # lanes by their outer borders (t from the reference line, left positive), or
            # by widths from the edge inside them: the centre halfway between its edges
            inner = [d[q][m] for q in range(3)]
            for lane in range(1, n + 1):
                kind, polys = lanes[lane]
                w = _poly_eval(polys, s[m])
                outer = [inner[q] + sign * w[q] for q in range(3)] if kind == "width" else w
                if lane == n:
                    for q in range(3):
                        d[q][m] = 0.5 * (inner[q] + outer[q])
                inner = outer
        return tuple(d)


# -- building the road ---------------------------------------------------------------
def _lane_curve(g, lanes, t):
    """:func:`_lane_curves` at parameters ``t`` of one geometry ``g``."""
    return _lane_curves([(g, t)], lanes)[0]


def _lane_curves(items, lanes):
    """:func:`_lane_curve` of several geometries at once: ``items`` ``[(g, t), ...]``.

    The same operations element by element as one call per item (the lines,
    arcs and spirals in one :func:`~lazyveh_ctrl.core.geometry.piece_delta`,
    the offsets in one :meth:`_Lanes.eval`), so a long road's lane pays
    numpy's per-call cost once per refinement round, not once per piece.
    Returns per item the lane's ``x, y, theta, kappa, dS/dt`` and the offset's
    ``d, d', d''``.
    """
    if not items:
        return []
    sizes = [t.size for _, t in items]
    at = np.cumsum([0, *sizes])
    t = np.concatenate([q for _, q in items])
    exact = np.repeat([g.kind in _EXACT for g, _ in items], sizes)
    cols = np.repeat(np.array([(g.x, g.y, g.hdg, g.k0, g.rate, g.length, g.s)
                               if g.kind in _EXACT else (0.0,) * 7 for g, _ in items]
                              ).reshape(-1, 7), sizes, axis=0).T
    x0, y0, hdg, k0, rate, length, s0 = (c[exact] for c in cols)
    te = t[exact]
    x, y, th, k, dk, w = (np.empty(t.size) for _ in range(6))
    dx, dy = geometry.piece_delta(hdg, k0, rate, length, te)
    x[exact], y[exact] = x0 + dx, y0 + dy
    th[exact] = hdg + te * (k0 + 0.5 * rate * te)
    k[exact], dk[exact], w[exact] = k0 + rate * te, rate, 1.0
    s_file = np.empty(t.size)
    s_file[exact] = s0 + te
    for i, (g, q) in enumerate(items):
        if g.kind not in _EXACT:
            sl = slice(at[i], at[i + 1])
            x[sl], y[sl], th[sl], k[sl], dk[sl], w[sl] = g.eval(q)
            s_file[sl] = g.s_of_t(q)
    d, d1, d2 = lanes.eval(s_file)
    a = 1.0 - d * k
    bad = ~(a > 0.0)
    if bad.any():
        j = int(np.argmax(bad))
        g = items[int(np.searchsorted(at, j, side="right")) - 1][0]
        radius = 1.0 / k[j]
        raise RoadDefinitionError(
            f"{g.where}: lane_id {lanes.lane_id} lies at d = {float(d[j]):.6g} m from the "
            f"reference line at s = {float(s_file[j]):.6g} m, beyond its radius 1/kappa = "
            f"{radius:.6g} m (kappa_lane = kappa / (1 - d kappa) needs d kappa < 1)",
            mentions=("lane_id",))
    b = d1
    h = np.hypot(a, b)
    kl = (a * a * k + a * d2 + b * (d1 * k + d * dk) + b * b * k) / h**3
    out = (x - d * np.sin(th), y + d * np.cos(th), th + np.arctan2(b, a), kl, w * h, d, d1, d2)
    return [tuple(q[at[i]:at[i + 1]] for q in out) for i in range(len(items))]


class _ChainAsk(NamedTuple):
    """A request of :func:`_interval`: ``chain`` (:func:`geometry.chain`'s arguments) at ``s``."""

    chain: tuple
    s: np.ndarray


def _drive(tasks, lanes):
    """Run :func:`_interval` generators in lockstep, their requests batched.

    Each generator yields a list of ``(g, t)``, receiving their lane curves
    (:func:`_lane_curves`), or of :class:`_ChainAsk`, receiving the chains'
    ``x, y`` at their points (:func:`geometry.chains`,
    :func:`geometry.evaluate_chains`: bit for bit one chain at a time); what
    it returns is its result, in ``tasks``' order.
    """
    gens = [_interval(*task) for task in tasks]
    out = [None] * len(gens)
    asks = {}
    for i, gen in enumerate(gens):
        try:
            asks[i] = next(gen)
        except StopIteration as stop:
            out[i] = stop.value
    while asks:
        keys = list(asks)
        flat = [item for i in keys for item in asks[i]]
        ask_chain = [isinstance(item, _ChainAsk) for item in flat]
        curves = iter(_lane_curves([q for q, c in zip(flat, ask_chain, strict=True) if not c],
                                   lanes))
        asked = [q for q, c in zip(flat, ask_chain, strict=True) if c]
        points = iter(geometry.evaluate_chains(geometry.chains([q.chain for q in asked]),
                                               [q.s for q in asked]))
        got = [next(points) if c else next(curves) for c in ask_chain]
        asks_next, at = {}, 0
        for i in keys:
            n = len(asks[i])
            try:
                asks_next[i] = gens[i].send(got[at:at + n])
            except StopIteration as stop:
                out[i] = stop.value
            at += n
        asks = asks_next
    return out


def _segment(length, k0, k1):
    if k0 == k1:
        return Line(length) if k0 == 0.0 else Arc(length, k0)
    return Clothoid(length, k0, k1)


def _interval(g, lanes, ta, tb, reach):
    """Segments of the lane over ``[ta, tb]`` of geometry ``g``, exact where they can be.

    A generator (run by :func:`_drive`): it yields the lane curves it needs,
    a list of ``(g, t)``, and its chains to check, and returns the segments, whether exact, check
    points (lane arc length from ``ta``, exact x, y) and nodes (lane arc
    length from ``ta``, the file's ``s``: the road roll's map). ``reach``
    [m]: how much road follows (its heading error at the end counts as
    ``reach`` times the angle).
    """
    probe = np.linspace(ta, tb, 9)
    const = False
    if g.kind in _EXACT:
        ((x, y, _, kl, sigma, d, d1, d2),) = yield [(g, probe)]
        const = not d1.any() and not d2.any() and np.all(d == d[0])
    if const and (d[0] == 0.0 or g.kind != "spiral"):
        scale = float(sigma[0])  # 1 - d kappa: constant on a line or an arc
        whole = ta == 0.0 and tb == g.t_end  # the file's numbers themselves
        length = (g.length if whole else tb - ta) * scale
        k0 = g.k0 + g.rate * ta
        k1 = g.k1 if g.kind == "spiral" and tb == g.t_end else g.k0 + g.rate * tb
        if d[0] != 0.0:
            k0 = k1 = float(kl[0])
        checks = ((probe - ta) * scale, x, y)
        nodes = (np.array([0.0, length]), g.s_of_t(np.array([ta, tb])))
        return [_segment(length, k0, k1)], True, checks, nodes
    tol = APPROXIMATION_TOLERANCE if lanes.lane_id is None else LANE_TOLERANCE
    t_nodes = np.array([ta, tb])
    ((*_, speed, _, _, _),) = yield [(g, _gl_nodes(t_nodes).ravel())]
    total = float(_gl_sum(t_nodes, speed)[0])
    n = max(1, math.ceil(total / 5.0))
    best = None
    while True:
        tn = np.linspace(ta, tb, n + 1)
        # check points: a quarter, a half and three quarters into each subdivision
        tq = (tn[:-1, None] + np.diff(tn)[:, None] * np.array([0.25, 0.5, 0.75])).ravel()
        start = np.repeat(tn[:-1], 3)
        (gl, nodes, sub, quarter) = yield [(g, _gl_nodes(tn).ravel()), (g, tn),
                                           (g, _gl_nodes(start, tq).ravel()), (g, tq)]
        h = _gl_sum(tn, gl[4])
        X, Y, T, K = nodes[:4]
        K = _heading_exact(h, T, K)
        sq = np.repeat(np.concatenate(([0.0], np.cumsum(h)[:-1])), 3)
        sq = sq + _gl_sum(start, sub[4], tq)
        xq, yq = quarter[:2]
        s_all = np.concatenate((sq, np.cumsum(h)))
        x_all = np.concatenate((xq, X[1:]))
        y_all = np.concatenate((yq, Y[1:]))
        # the chain of the round, at the check points
        ((ex, ey),) = yield [_ChainAsk((h, K[:-1], K[1:], X[0], Y[0], T[0]), s_all)]
        turn = T[0] + math.fsum(0.5 * h * (K[:-1] + K[1:]))
        # a heading error at the end moves all the road after it: count it over ``reach``
        err = max(float(np.max(np.hypot(ex - x_all, ey - y_all))), abs(turn - T[-1]) * reach)
        if best is None or err < best[0]:
            best = (err, K, (s_all, x_all, y_all), tn, h)
        if err <= tol or 2 * n > MAX_SUBDIVISIONS:
            break
        n *= 2
    _, K, checks, tn, h = best
    segs = [_segment(float(L), float(a), float(b)) for L, a, b in zip(h, K[:-1], K[1:],
                                                                        strict=True)]
    return segs, False, checks, (np.concatenate([[0.0], np.cumsum(h)]), g.s_of_t(tn))


def _gl_nodes(t_start, t_end=None):
    """8-point Gauss-Legendre nodes over each interval: between ``t_start`` and ``t_end``.

    ``t_end`` omitted: between consecutive ``t_start`` (one interval fewer).
    """
    a, b = (t_start[:-1], t_start[1:]) if t_end is None else (t_start, t_end)
    h = b - a if t_end is not None else np.diff(t_start)
    return a[:, None] + 0.5 * h[:, None] * (_GL_X[None, :] + 1.0)


def _gl_sum(t_start, speed, t_end=None):
    """Lane arc length over each interval of :func:`_gl_nodes` from ``dS/dt`` at its nodes."""
    h = np.diff(t_start) if t_end is None else t_end - t_start
    return 0.5 * h * (speed.reshape(h.size, _GL_X.size) @ _GL_W)


def _heading_exact(h, theta, kappa):
    r"""Node curvatures whose chain turns by the exact heading change over each piece.

    Curvature linear between nodes misses the turn of piece ``i`` by the
    trapezoid rule's error ``r_i = dtheta_i - h_i (k_i + k_(i+1)) / 2``
    (:math:`O(h^3 \kappa'')`, the same sign piece after piece: an error growing
    as :math:`O(h^2)` along the road). Moving the interior nodes by ``c`` with
    ``h_i (c_i + c_(i+1)) / 2 = r_i``, ``c_0 = 0`` (the end curvatures stay
    exact, so the joins stay G2), makes the heading exact at every node but
    the last piece's; that piece's miss is spread evenly over the interior
    nodes, so that the chain ends on the exact heading (what follows it starts
    right) and every node is off by at most that miss: :math:`O(h^4)`.
    """
    res = np.diff(theta) - 0.5 * h * (kappa[:-1] + kappa[1:])
    c = np.zeros(kappa.size)
    for i in range(kappa.size - 2):
        c[i + 1] = 2.0 * res[i] / h[i] - c[i]
    if kappa.size > 2:  # the last piece's miss, spread over the interior nodes
        miss = math.fsum(res) - math.fsum(0.5 * h * (c[:-1] + c[1:]))
        c[1:-1] += miss / math.fsum(0.5 * (h[:-1] + h[1:]))
    return kappa + c


def _pick_road(root, road_id, path):
    roads = root.findall("road")
    ids = [r.get("id") for r in roads]
    if road_id is None:
        if len(roads) != 1:
            raise RoadDefinitionError(
                f"road_id must name one of the {len(roads)} roads of {_FILE} {str(path)!r} "
                f"(ids {ids}), got None", argument="road_id")
        return roads[0]
    for r in roads:
        if r.get("id") == str(road_id):
            return r
    raise RoadDefinitionError(f"road_id must be one of {ids} (the roads of {_FILE} "
                              f"{str(path)!r}), got {road_id!r}", argument="road_id")


_EXACT = ("line", "arc", "spiral")


def _file_pieces(geoms) -> geometry.Pieces:
    """The file's lines, arcs and spirals from their own poses, as the core evaluates them.

    A polynomial's entry is a placeholder (a line) that is never evaluated.
    """
    rows = [(g.s, g.x, g.y, g.hdg, g.k0, g.rate, g.length) if g.kind in _EXACT else
            (g.s, g.x, g.y, g.hdg, 0.0, 0.0, g.length) for g in geoms]
    return geometry.Pieces(*(np.array(c, dtype=float) for c in zip(*rows, strict=True)))


def _ends(geoms, file_pieces):
    """End pose ``x, y, theta`` of every geometry (the exact ones in one batch)."""
    n = len(geoms)
    idx = np.arange(n)
    x, y, th, _ = geometry.evaluate(file_pieces, file_pieces.s0 + file_pieces.length, index=idx)
    for i, g in enumerate(geoms):
        if g.kind not in _EXACT:
            x[i], y[i], th[i], *_ = (float(v) for v in g.eval(np.array(g.t_end)))
    return x, y, th


def _check_joins(geoms, file_pieces, where):
    if len(geoms) < 2:
        return
    x, y, th = _ends(geoms, file_pieces)
    nxt = file_pieces
    gap = np.hypot(x[:-1] - nxt.x0[1:], y[:-1] - nxt.y0[1:])
    kink = np.abs(geometry.wrap_angle(nxt.theta0[1:] - th[:-1]))
    s_gap = np.abs(nxt.s0[1:] - (nxt.s0[:-1] + nxt.length[:-1]))
    bad = (gap > GAP_TOLERANCE) | (s_gap > GAP_TOLERANCE) | (kink > KINK_TOLERANCE)
    for i in np.flatnonzero(bad)[:1]:
        a, b = geoms[i], geoms[i + 1]
        for size, tol, unit, what in ((gap[i], GAP_TOLERANCE, "m", "position gap"),
                                      (s_gap[i], GAP_TOLERANCE, "m", "gap in s"),
                                      (kink[i], KINK_TOLERANCE, "rad", "heading kink")):
            if size > tol:
                raise RoadDefinitionError(
                    f"{where}: {what} of {size:.3g} {unit} between geometry[{a.index}] "
                    f"(<{a.kind}>, s = {a.s:g} m) and geometry[{b.index}] (<{b.kind}>, s = "
                    f"{b.s:g} m) at x = {b.x:.6g} m, y = {b.y:.6g} m, above the tolerance "
                    f"{tol:g} {unit}; pass allow_gaps=True (--allow-gaps) to chain the pieces "
                    "anyway")


def _file_piece(g, gi, ta, tb):
    """The reference line's own line, arc or spiral over ``[ta, tb]`` and its check points."""
    length = g.length if ta == 0.0 and tb == g.t_end else tb - ta
    k1 = g.k1 if g.kind == "spiral" and tb == g.t_end else g.k0 + g.rate * tb
    segs = [_segment(length, g.k0 + g.rate * ta, k1)]
    u = np.array([0.0, 0.5, 1.0]) * length
    return segs, True, (u, g.s + ta + u, gi), None


def _cut_error(g, sa, sb, exc):
    """The error of the cut ``[sa, sb]`` of geometry ``g`` that raised ``exc``."""
    if isinstance(exc, FloatingPointError):  # a polynomial's zero tangent (_Geometry.eval)
        return RoadDefinitionError(
            f"{g.where}: the curve has no tangent somewhere in s = {sa:g} .. {sb:g} m "
            "(a cusp: u' = v' = 0); a plan-view curve must be regular")
    if str(exc).startswith(_FILE):
        return exc
    return RoadDefinitionError(f"{g.where} at s = {sa:g} .. {sb:g} m: {exc}")


def _start(g, lanes, ta):
    x0, y0, th0, *_ = _lane_curve(g, lanes, np.array([ta]))
    return Start(float(x0[0]), float(y0[0]), float(th0[0]))


def read(path, road_id=None, lane_id=None, s_range=None, *, allow_gaps: bool = False
         ) -> Imported:
    """Import the plan view of one road of an OpenDRIVE file, or one lane of it.

    Parameters
    ----------
    path : path-like
        The ``.xodr`` file (at most :data:`~lazyveh_ctrl.errors.MAX_FILE_BYTES`).
    road_id : str or int, optional
        The road's ``id``; may be left out when the file holds one road.
    lane_id : int, optional
        The lane whose centre line is imported: positive left of the
        reference line, negative right, 0 the centre lane (the
        ``laneOffset`` line). Default: the reference line itself.
    s_range : (float, float), optional
        The part of the reference line ``[s_start, s_end]`` [m] (the file's
        ``s``) to import. Default: all of it.
    allow_gaps : bool
        Chain the pieces even where a join has a gap above
        :data:`GAP_TOLERANCE` or a kink above :data:`KINK_TOLERANCE`
        (default: refuse; the measured error then includes the gaps).

    Returns
    -------
    Imported
        The :class:`~lazyveh_ctrl.roads.Road`, the source piece of each
        segment, and the largest distance to the exact curve measured.

    Raises
    ------
    RoadDefinitionError
        Not XML, a DTD or an entity, not OpenDRIVE, an unknown or missing
        road or lane, an unsupported geometry (named with its ``s``), a gap
        or kink (with position and size), an offset beyond the radius, a
        file above the size limit: the message names the element, the
        attribute, the value and what is allowed.
    """
    root = _parse(path)
    road_el = _pick_road(root, road_id, path)
    rid = road_el.get("id")
    where = f"{_FILE} {str(path)!r} road {rid}"
    if lane_id is not None and (isinstance(lane_id, bool) or not isinstance(lane_id, int)):
        raise RoadDefinitionError(f"lane_id must be an integer (OpenDRIVE lane id: > 0 left, "
                                  f"< 0 right, 0 centre), got {lane_id!r}", argument="lane_id")
    geom_els = road_el.findall("planView/geometry")
    if not geom_els:
        raise RoadDefinitionError(f"{where}: <planView> holds no <geometry>")
    geoms = [_Geometry(i, el, f"{where} geometry[{i}]") for i, el in enumerate(geom_els)]
    geoms.sort(key=lambda g: g.s)
    file_pieces = _file_pieces(geoms)
    if not allow_gaps:
        _check_joins(geoms, file_pieces, where)
    s_lo, s_hi = geoms[0].s, geoms[-1].s + geoms[-1].length
    if s_range is not None:
        try:
            a, b = (float(v) for v in s_range)
        except (TypeError, ValueError):
            raise RoadDefinitionError(f"s_range must be two numbers (s_start, s_end) [m], got "
                                      f"{s_range!r}", argument="s_range") from None
        if not (s_lo <= a < b <= s_hi):
            raise RoadDefinitionError(
                f"s_range must satisfy {s_lo:g} <= s_start < s_end <= {s_hi:g} m (the road's "
                f"reference line), got {plain(a)}, {plain(b)}", argument="s_range")
        s_lo, s_hi = a, b
    lanes = _Lanes(road_el, lane_id, where, s_lo, s_hi)
    cuts = sorted({s_lo, s_hi, *(g.s for g in geoms), *lanes.breaks})
    cuts = [c for c in cuts if s_lo <= c <= s_hi]
    g_starts = [g.s for g in geoms]
    work = []  # per cut: geometry, its index, s and t at both ends, the road after it
    for sa, sb in zip(cuts, cuts[1:], strict=False):
        if sb - sa < LENGTH_RANGE[0]:  # a sliver below the shortest segment: measured
            continue
        gi = max(0, bisect.bisect_right(g_starts, sa + 1e-12 * max(1.0, abs(sa))) - 1)
        g = geoms[gi]
        s_next = geoms[gi + 1].s if gi + 1 < len(geoms) else g.s + g.length
        ta = 0.0 if sa <= g.s else float(g.t_of_s(np.array(sa)))
        tb = g.t_end if sb >= s_next else float(g.t_of_s(np.array(sb)))
        work.append((g, gi, sa, sb, ta, tb, s_hi - sb))
    own = [lane_id is None and w[0].kind in _EXACT for w in work]
    tasks = [(g, lanes, ta, tb, reach) for (g, _, _, _, ta, tb, reach), o in
             zip(work, own, strict=True) if not o]
    try:  # every cut's lane curves batched, round by round
        start = _start(work[0][0], lanes, work[0][4]) if work else None
        built = iter(_drive(tasks, lanes))
    except (FloatingPointError, RoadDefinitionError):
        # one cut at a time, in order, to name the first that fails
        for k, (g, _, sa, sb, ta, tb, reach) in enumerate(work):
            try:
                if k == 0:
                    _start(g, lanes, ta)
                if not own[k]:
                    _drive([(g, lanes, ta, tb, reach)], lanes)
            except (FloatingPointError, RoadDefinitionError) as exc:
                raise _cut_error(g, sa, sb, exc) from None
        raise
    segments, pieces, checks, spans = [], [], [], []
    s_road = 0.0
    for (g, gi, sa, sb, ta, tb, _), o in zip(work, own, strict=True):
        try:
            segs, exact, (sc, xc, yc), nodes = (_file_piece(g, gi, ta, tb) if o else
                                                 next(built))
        except RoadDefinitionError as exc:
            raise _cut_error(g, sa, sb, exc) from None
        pieces.append([g.index, g.kind, sa, sb, len(segments), len(segs), exact])
        checks.append((s_road + sc, xc, yc))
        segments += segs
        if nodes is not None:  # the lane's arc length against the file's s, node by node
            n_lane, n_file = nodes
            spans += zip(n_file[:-1], n_file[1:], (s_road + n_lane)[:-1],
                         (s_road + n_lane)[1:], strict=True)
        s_road += math.fsum(s.length for s in segs)
    name = road_el.get("name") or f"{Path(path).name} road {rid}"
    if lane_id is not None:
        name += f" lane {lane_id}"
    if lane_id is None:  # the reference line's arc length is the file's s
        spans = [(s_lo, s_hi, 0.0, s_hi - s_lo)]
    bank = _bank(_superelevation(road_el, where), spans, s_road, where)
    road = Road(tuple(segments), start, name, bank)
    # every check point in one batch: the road there against the exact curve
    sizes = [len(c[0]) for c in checks]
    s_all = np.concatenate([c[0] for c in checks])
    xs, ys = np.empty(s_all.size), np.empty(s_all.size)
    at = np.cumsum([0, *sizes])
    on_file = [i for i, c in enumerate(checks) if isinstance(c[2], int)]
    if on_file:
        rows = np.concatenate([np.arange(at[i], at[i + 1]) for i in on_file])
        s_file = np.concatenate([checks[i][1] for i in on_file])
        index = np.concatenate([np.full(sizes[i], checks[i][2]) for i in on_file])
        xs[rows], ys[rows], _, _ = geometry.evaluate(file_pieces, s_file, index=index)
    for i, c in enumerate(checks):
        if not isinstance(c[2], int):
            xs[at[i]:at[i + 1]], ys[at[i]:at[i + 1]] = c[1], c[2]
    ex, ey = road.position(s_all)
    dist = np.maximum.reduceat(np.hypot(ex - xs, ey - ys), at[:-1])
    out = tuple(Piece(*p, float(e)) for p, e in zip(pieces, dist, strict=True))
    return Imported(road, rid, lane_id, out, max(p.error for p in out))


# -- the road roll ------------------------------------------------------------------
def _superelevation(road_el, where) -> list[_Poly]:
    """The ``<lateralProfile>``'s ``<superelevation>`` records, sorted by ``s``.

    ``<crossfall>`` (OpenDRIVE 1.4, one side's fall) and a ``<shape>`` that is not
    flat would change the roll under a lane in ways the road roll does not hold:
    refused, named with their ``s``, never ignored.
    """
    profile = road_el.find("lateralProfile")
    if profile is None:
        return []
    for tag in ("crossfall", "shape"):
        for el in profile.iterfind(tag):
            coeffs = [_num(el, k, "m", f"{where} <lateralProfile> <{tag}>", 0.0) for k in "abcd"]
            if tag == "crossfall" or any(coeffs):
                s = el.get("s")
                raise RoadDefinitionError(
                    f"{where}: <lateralProfile> <{tag} s={s}> is not supported (the road roll "
                    "is read from <superelevation>, a roll of the whole cross section)")
    out = []
    units = {"a": "rad", "b": "rad/m", "c": "rad/m^2", "d": "rad/m^3"}
    for el in profile.iterfind("superelevation"):
        w = f"{where} <lateralProfile> <superelevation>"
        s = _num(el, "s", "m", w)
        out.append(_Poly(s, tuple(_num(el, k, u, w) for k, u in units.items())))
    out.sort(key=lambda p: p.s)
    return out


def _bank(records, spans, length: float, where) -> Bank | None:
    r"""The imported road's :class:`~lazyveh_ctrl.roads.Bank` from the file's records.

    ``spans`` maps the file's ``s`` to the road's: ``(s_a, s_b, r_a, r_b)``,
    affine in between (the reference line: :math:`r = s - s_a`, exact; a
    lane: its own arc length, exact on lines and arcs). A record in force at
    a span's start is re-expanded there,
    :math:`\phi(r) = P(u_0 + \lambda (r - r_a))`, :math:`\lambda = (s_b - s_a)/(r_b - r_a)`:
    the same cubic, its coefficients scaled by powers of :math:`\lambda`.
    """
    if not records or all(not any(p.c) for p in records):
        return None
    starts = [p.s for p in records]
    rows = []
    for sa, sb, ra, rb in spans:
        lam = (sb - sa) / (rb - ra)
        inside = [sa] + starts[bisect.bisect_right(starts, sa):bisect.bisect_left(starts, sb)]
        for sigma in inside:
            j = bisect.bisect_right(starts, sigma + 1e-12 * max(1.0, abs(sigma))) - 1
            r = ra + (sigma - sa) / lam if sigma > sa else ra
            if j < 0:
                rows.append((r, 0.0, 0.0, 0.0, 0.0))
                continue
            a, b, c, d = records[j].c
            u = max(sigma - records[j].s, 0.0)
            rows.append((r, a + u * (b + u * (c + u * d)), lam * (b + u * (2 * c + 3 * d * u)),
                         lam**2 * (c + 3 * d * u), lam**3 * d))
    rows = [row for row in rows if row[0] < length]
    # a record equal to the one before it, continued, is that one (the reference line's
    # records stay the file's)
    keep = [rows[0]]
    for row in rows[1:]:
        prev = keep[-1]
        u = row[0] - prev[0]
        cont = (prev[1] + u * (prev[2] + u * (prev[3] + u * prev[4])),
                prev[2] + u * (2 * prev[3] + 3 * prev[4] * u), prev[3] + 3 * prev[4] * u,
                prev[4])
        if not all(abs(x - y) <= 1e-15 * (1 + abs(y)) for x, y in zip(cont, row[1:],
                                                                       strict=True)):
            keep.append(row)
    try:
        return Bank(*zip(*keep, strict=True))
    except RoadDefinitionError as exc:
        raise RoadDefinitionError(f"{where}: <superelevation>: {exc}") from None


# -- writing ----------------------------------------------------------------------
def _f(v) -> str:
    return repr(float(v))


def write(road: Road, path, lane_width: float = 3.5, road_id: str = "1") -> Path:
    """Write ``road`` as an OpenDRIVE 1.6 file: one road, one driving lane each way.

    Parameters
    ----------
    road : Road
        The road: its segments become the plan view's ``line``, ``arc`` and
        ``spiral`` geometries, each with the pose where it starts (every
        number written in full, so :func:`read` returns the same pieces).
    path : path-like
        The ``.xodr`` file written.
    lane_width : float
        Width of each of the two driving lanes [m], > 0 (default 3.5).
    road_id : str
        The road's ``id`` (default ``"1"``).

    Returns
    -------
    pathlib.Path
    """
    lane_width = check_positive("lane_width", lane_width, "m", RoadDefinitionError)
    p = road.pieces
    root = ET.Element("OpenDRIVE")
    ET.SubElement(root, "header", revMajor="1", revMinor="6", name=road.name,
                  version="1.0", vendor="lazyveh-ctrl")
    r = ET.SubElement(root, "road", name=road.name, length=_f(road.length), id=str(road_id),
                      junction="-1")
    ET.SubElement(r, "link")
    ET.SubElement(r, "type", s="0.0", type="rural")
    plan = ET.SubElement(r, "planView")
    for i, seg in enumerate(road.segments):
        geo = ET.SubElement(plan, "geometry", s=_f(p.s0[i]), x=_f(p.x0[i]), y=_f(p.y0[i]),
                            hdg=_f(p.theta0[i]), length=_f(seg.length))
        if seg.kind == "line":
            ET.SubElement(geo, "line")
        elif seg.kind == "arc":
            ET.SubElement(geo, "arc", curvature=_f(seg.curvature))
        else:
            ET.SubElement(geo, "spiral", curvStart=_f(seg.curvature_start),
                          curvEnd=_f(seg.curvature_end))
    ET.SubElement(r, "elevationProfile")
    lateral = ET.SubElement(r, "lateralProfile")
    if road.bank is not None:  # the road roll, OpenDRIVE's sign and records
        for row in zip(road.bank.s, road.bank.a, road.bank.b, road.bank.c, road.bank.d,
                       strict=True):
            ET.SubElement(lateral, "superelevation", **dict(zip("sabcd", map(_f, row),
                                                                strict=True)))
    lanes = ET.SubElement(r, "lanes")
    ET.SubElement(lanes, "laneOffset", s="0.0", a="0.0", b="0.0", c="0.0", d="0.0")
    sec = ET.SubElement(lanes, "laneSection", s="0.0")
    for side, lid, mark in (("left", "1", "solid"), ("center", "0", "broken"),
                            ("right", "-1", "solid")):
        group = ET.SubElement(sec, side)
        lane = ET.SubElement(group, "lane", id=lid, type="driving" if lid != "0" else "none",
                             level="false")
        ET.SubElement(lane, "link")
        if lid != "0":
            ET.SubElement(lane, "width", sOffset="0.0", a=_f(lane_width), b="0.0", c="0.0",
                          d="0.0")
        ET.SubElement(lane, "roadMark", sOffset="0.0", type=mark, weight="standard",
                      color="standard", width="0.12", laneChange="none" if lid != "0" else
                      "both")
    ET.indent(root)
    path = Path(path)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path
