r"""Reference road profiles: lines, arcs and clothoids (Sect. 1.3.3).

A :class:`Road` chains :class:`Line`, :class:`Arc` and :class:`Clothoid`
segments exactly, end to start, from a :class:`Start` pose. Every query is
vectorised over the arc length ``s`` [m]. Roads are read from and written to
TOML files; the chapter's two sample roads are built from their exact
construction (:func:`chapter_road_1`, :func:`chapter_road_2`, numbers in
:func:`chapter_construction`) and shipped as presets.

Conventions: heading ``theta`` [rad] is measured from the global x axis,
counter-clockwise, and is not wrapped (road 2 ends at :math:`2\pi`);
curvature [1/m] is positive for left turns; at a join the later segment is
used; outside ``[0, length]`` the road continues along its end tangents.
Segments are counted from 0, as in ``road.segments[i]``, wherever an index is
shown (error messages, :meth:`Road.segment_index`, the feasibility findings,
``road check``).

Examples
--------
>>> road = Road([Line(50.0), Clothoid(50.0, 0.0, 0.01), Arc(100.0, 0.01)])
>>> float(road.length)
200.0
>>> [round(float(v), 6) for v in road.position(50.0)]
[50.0, 0.0]
"""

from __future__ import annotations

import bisect
import json
import math
import numbers
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from importlib.resources import files
from pathlib import Path
from typing import ClassVar, NamedTuple

import numpy as np

from .core import geometry
from .core.reprs import brief, short_repr
from .errors import (
    CurvatureDiscontinuityWarning,
    OptionError,
    RoadDefinitionError,
    RoadQueryError,
    check_memory,
    plain,
    read_toml,
)

__all__ = [
    "LENGTH_RANGE",
    "MAX_CURVATURE",
    "MAX_ROAD_LENGTH",
    "MAX_QUERY",
    "MAX_START",
    "SAMPLE_BYTES",
    "MAX_BANK",
    "Arc",
    "Bank",
    "Clothoid",
    "Continuity",
    "Line",
    "Projection",
    "Road",
    "RoadSamples",
    "Start",
    "chapter_construction",
    "chapter_road_1",
    "chapter_road_2",
    "from_opendrive",
    "presets",
]


#: Length of one segment [m], closed range: 1 mm to 1000 km.
LENGTH_RANGE = (1e-3, 1e6)
#: Longest road [m] (sum of its segments): 10,000 km.
MAX_ROAD_LENGTH = 1e7
#: Largest curvature magnitude [1/m] (a radius of 1 mm).
MAX_CURVATURE = 1e3
#: Largest start coordinate magnitude [m] (1e6 km) and heading magnitude [rad].
MAX_START = {"x": 1e9, "y": 1e9, "heading": 1e3}
#: Largest magnitude of an arc length or a coordinate given to a road query [m] (1e9 km:
#: a road lies within 1.01e9 m of the origin, and squared distances stay finite).
MAX_QUERY = 1e12
#: Largest road roll magnitude [rad] anywhere on a road (45 degrees; the steepest
#: banked race-track turns are about 33 degrees, road superelevation below 12 %).
MAX_BANK = math.pi / 4
#: Peak memory of :meth:`Road.evaluate` per arc length [bytes] (tracemalloc measured
#: 211 B: the five results and the temporaries of the pieces' closed forms).
SAMPLE_BYTES = 220


def _real(owner: str, field: str, value, unit: str, positive: bool = False,
          bound=None) -> float:
    """A finite real number (> 0, within ``bound``), or :class:`RoadDefinitionError`."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise RoadDefinitionError(
            f"{owner}: {field} must be a real number [{unit}], got {value!r}"
        )
    try:
        v = float(value)
    except OverflowError:  # an int beyond the float range
        v = math.inf
    low, high = bound if bound is not None else (-math.inf, math.inf)
    if not (math.isfinite(v) and low <= v <= high and (v > 0 or not positive)):
        allowed = (f"between {low:g} and {high:g} {unit}" if bound is not None else
                   f"finite and > 0 {unit}" if positive else f"finite {unit}")
        raise RoadDefinitionError(f"{owner}: {field} must be {allowed}, got {plain(value)}")
    return v


def _length(owner: str, value) -> float:
    return _real(owner, "length", value, "m", bound=LENGTH_RANGE)


def _curvature(owner: str, field: str, value) -> float:
    return _real(owner, field, value, "1/m", bound=(-MAX_CURVATURE, MAX_CURVATURE))


@dataclass(frozen=True)
class Line:
    """Straight segment.

    Parameters
    ----------
    length : float
        Length [m], finite and > 0.
    """

    length: float
    kind: ClassVar[str] = "line"

    def __post_init__(self):
        object.__setattr__(self, "length", _length("Line", self.length))

    @property
    def curvature_start(self) -> float:
        """Curvature at the start [1/m] (0)."""
        return 0.0

    @property
    def curvature_end(self) -> float:
        """Curvature at the end [1/m] (0)."""
        return 0.0


@dataclass(frozen=True)
class Arc:
    """Circular arc of constant curvature (left turn positive).

    Parameters
    ----------
    length : float
        Length [m], finite and > 0.
    curvature : float
        Curvature :math:`1/R` [1/m], finite; negative turns right.
    """

    length: float
    curvature: float
    kind: ClassVar[str] = "arc"

    def __post_init__(self):
        object.__setattr__(self, "length", _length("Arc", self.length))
        object.__setattr__(self, "curvature", _curvature("Arc", "curvature", self.curvature))

    @classmethod
    def from_radius(cls, length: float, radius: float) -> Arc:
        r"""An arc from its signed radius: ``Arc(length, 1 / radius)``.

        Parameters
        ----------
        length : float
            Length [m], finite and > 0.
        radius : float
            Signed radius :math:`R` [m]: positive turns left, negative turns
            right (the sign of the curvature); finite, with
            :math:`|R| \ge` 1 mm (1 / :data:`MAX_CURVATURE`). A straight is
            a :class:`Line`.

        Examples
        --------
        >>> Arc.from_radius(100.0, -250.0)
        Arc(length=100.0, curvature=-0.004)
        """
        r = _real("Arc", "radius", radius, "m")
        if not abs(r) >= 1.0 / MAX_CURVATURE:
            raise RoadDefinitionError(
                f"Arc: radius must be finite with magnitude >= {1.0 / MAX_CURVATURE:g} m "
                f"(negative turns right; a straight is a line), got {radius!r}")
        return cls(length, 1.0 / r)

    @property
    def curvature_start(self) -> float:
        """Curvature at the start [1/m]."""
        return self.curvature

    @property
    def curvature_end(self) -> float:
        """Curvature at the end [1/m]."""
        return self.curvature


@dataclass(frozen=True)
class Clothoid:
    r"""Clothoid (Euler spiral): curvature linear in arc length, eqs. (1.80)-(1.84).

    Parameters
    ----------
    length : float
        Length [m], finite and > 0.
    curvature_start, curvature_end : float
        Curvatures at both ends [1/m], finite, any sign.
    """

    length: float
    curvature_start: float
    curvature_end: float
    kind: ClassVar[str] = "clothoid"

    def __post_init__(self):
        object.__setattr__(self, "length", _length("Clothoid", self.length))
        for f in ("curvature_start", "curvature_end"):
            object.__setattr__(self, f, _curvature("Clothoid", f, getattr(self, f)))

    @classmethod
    def from_parametric(cls, a: float, t_start: float, t_end: float) -> Clothoid:
        r"""Piece ``t_start <= t <= t_end`` of the chapter's spiral of scale ``a``.

        Parameters
        ----------
        a : float
            Spiral scale [m], > 0.
        t_start, t_end : float
            Spiral parameters [-], ``t_end > t_start``.

        Notes
        -----
        Eqs. (1.82)-(1.83): :math:`s = a t`, :math:`\kappa = \pi t / a`.
        Place it with :meth:`start_pose_parametric` to coincide with eqs.
        (1.80)-(1.81).
        """
        a = _real("Clothoid.from_parametric", "a", a, "m", True)
        t0 = _real("Clothoid.from_parametric", "t_start", t_start, "-")
        t1 = _real("Clothoid.from_parametric", "t_end", t_end, "-")
        if t1 <= t0:
            raise RoadDefinitionError(
                f"Clothoid.from_parametric: t_end must be > t_start = {t0!r}, got {t1!r}"
            )
        return cls(a * (t1 - t0), math.pi * t0 / a, math.pi * t1 / a)

    @staticmethod
    def start_pose_parametric(a: float, t: float) -> Start:
        """Pose of the chapter's spiral, eqs. (1.80)-(1.81) and (1.84), at ``t``."""
        x, y, theta, _ = geometry.fresnel_point(a, t)
        return Start(float(x), float(y), float(theta))


@dataclass(frozen=True)
class Bank:
    r"""Road roll :math:`\phi(s)` [rad]: a piecewise cubic in the arc length.

    The road's cross section is rolled by :math:`\phi` about its forward
    direction, as OpenDRIVE's ``<superelevation>``: record ``i`` holds from
    ``s[i]`` to the next record (the last one to the road's end),

    .. math:: \phi(s) = a_i + b_i u + c_i u^2 + d_i u^3,\qquad u = s - s_i,

    and the road is flat (:math:`\phi = 0`) before the first record. Before
    the road's start and past its end (where the road continues along its
    end tangents) the roll at the end is held.

    **Sign convention** (OpenDRIVE's, and openpilot's road roll): a positive
    :math:`\phi` is a right-hand rotation about the forward axis, the road
    *falling to the right* (its left edge higher). Gravity then pulls a car
    to its right, :math:`\dot v_y \mathrel{+}= -g\sin\phi`
    (:func:`lazyveh_ctrl.path_model`); a left turn (:math:`\kappa > 0`) is
    banked into the curve with :math:`\phi < 0`, a right turn with
    :math:`\phi > 0`.

    Parameters
    ----------
    s : sequence of float
        Start of each record [m], strictly increasing, >= 0.
    a, b, c, d : sequence of float
        The cubic's coefficients [rad, rad/m, rad/m^2, rad/m^3], one per
        record, finite.

    Examples
    --------
    >>> Bank.constant(-0.1).s, Bank.constant(-0.1).a
    ((0.0,), (-0.1,))
    """

    s: tuple[float, ...]
    a: tuple[float, ...]
    b: tuple[float, ...]
    c: tuple[float, ...]
    d: tuple[float, ...]

    def __post_init__(self):
        units = {"s": "m", "a": "rad", "b": "rad/m", "c": "rad/m^2", "d": "rad/m^3"}
        n = None
        for f, unit in units.items():
            try:
                values = tuple(getattr(self, f))
            except TypeError:
                raise RoadDefinitionError(
                    f"Bank: {f} must be a sequence of real numbers [{unit}], got "
                    f"{getattr(self, f)!r}") from None
            bound = (0.0, MAX_ROAD_LENGTH) if f == "s" else None
            values = tuple(_real("Bank", f"{f}[{i}]", v, unit, bound=bound)
                           for i, v in enumerate(values))
            if n is None:
                n = len(values)
                if n == 0:
                    raise RoadDefinitionError("Bank: s must hold at least one record, got 0")
            elif len(values) != n:
                raise RoadDefinitionError(
                    f"Bank: {f} must hold one value per record ({n}, as s), got {len(values)}")
            object.__setattr__(self, f, values)
        bad = [i for i in range(1, n) if not self.s[i] > self.s[i - 1]]
        if bad:
            i = bad[0]
            raise RoadDefinitionError(
                f"Bank: s must be strictly increasing [m], got s[{i}] = {self.s[i]!r} after "
                f"s[{i - 1}] = {self.s[i - 1]!r}")

    @classmethod
    def constant(cls, phi: float) -> Bank:
        """A road rolled by ``phi`` [rad] all along."""
        return cls((0.0,), (phi,), (0.0,), (0.0,), (0.0,))

    @property
    def flat(self) -> bool:
        """Every coefficient is zero: no roll anywhere."""
        return not any(any(getattr(self, f)) for f in "abcd")

    def evaluate(self, s, length: float) -> tuple[np.ndarray, np.ndarray]:
        r"""Roll :math:`\phi` [rad] and its slope :math:`d\phi/ds` [rad/m] at ``s`` [m].

        ``length`` [m] is the road's: outside ``[0, length]`` the roll at the
        nearer end is held (slope 0).
        """
        s = np.asarray(s, dtype=float)
        q = np.clip(s, 0.0, length)
        idx = np.searchsorted(np.array(self.s), q, side="right") - 1
        j = np.maximum(idx, 0)
        a, b, c, d = (np.array(getattr(self, f))[j] for f in "abcd")
        u = q - np.array(self.s)[j]
        phi = a + u * (b + u * (c + u * d))
        slope = b + u * (2.0 * c + 3.0 * d * u)
        before = idx < 0
        phi = np.where(before, 0.0, phi)
        slope = np.where(before | (s < 0.0) | (s > length), 0.0, slope)
        return phi, slope

    def at(self, s: float, length: float) -> float:
        r""":math:`\phi` [rad] at one arc length ``s`` [m], on Python floats (an ODE's call).

        The same operations as :meth:`evaluate` at one point.
        """
        q = min(max(s, 0.0), length)
        i = bisect.bisect_right(self.s, q) - 1
        if i < 0:
            return 0.0
        u = q - self.s[i]
        return self.a[i] + u * (self.b[i] + u * (self.c[i] + u * self.d[i]))

    def max_abs(self, length: float) -> tuple[float, float]:
        r"""The largest :math:`|\phi|` on ``[0, length]`` [rad] and an ``s`` [m] where it is.

        Exact: each cubic at the ends of its interval and where its slope is zero.
        """
        best, where = 0.0, 0.0
        ends = list(self.s[1:]) + [length]
        for i, (s0, s1) in enumerate(zip(self.s, ends, strict=True)):
            if s0 >= length:
                break
            s1 = min(s1, length)
            a, b, c, d = self.a[i], self.b[i], self.c[i], self.d[i]
            cand = [0.0, s1 - s0]
            roots = np.roots([3.0 * d, 2.0 * c, b]) if (d or c) else []
            cand += [float(r.real) for r in roots
                     if abs(r.imag) <= 1e-12 * (1 + abs(r)) and 0.0 < r.real < s1 - s0]
            for u in cand:
                v = abs(a + u * (b + u * (c + u * d)))
                if v > best:
                    best, where = v, s0 + u
        return best, where


Segment = Line | Arc | Clothoid
_SEGMENT_TYPES = {cls.kind: cls for cls in (Line, Arc, Clothoid)}
_SEGMENT_FIELDS = {
    "line": {"length": "m"},
    "arc": {"length": "m", "curvature": "1/m"},
    "clothoid": {"length": "m", "curvature_start": "1/m", "curvature_end": "1/m"},
}


@dataclass(frozen=True)
class Start:
    """Start pose of a road: position [m] and heading [rad] from the x axis."""

    x: float = 0.0
    y: float = 0.0
    heading: float = 0.0

    def __post_init__(self):
        units = {"x": "m", "y": "m", "heading": "rad"}
        for f, unit in units.items():
            bound = (-MAX_START[f], MAX_START[f])
            object.__setattr__(self, f, _real("Start", f, getattr(self, f), unit, bound=bound))


class RoadSamples(NamedTuple):
    """Road evaluated at arc lengths ``s`` [m]."""

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    kappa: np.ndarray

    def __repr__(self) -> str:
        return short_repr(self, "s", "x", "y", "heading", "kappa")


class Continuity(NamedTuple):
    """Gaps at the joins between segments (one entry per join)."""

    s: np.ndarray  #: arc length of the join [m]
    position_gap: np.ndarray  #: G0 gap, distance between both sides [m]
    heading_gap: np.ndarray  #: G1 gap, wrapped heading difference [rad]
    curvature_jump: np.ndarray  #: G2 jump, later minus earlier curvature [1/m]

    def __repr__(self) -> str:
        return short_repr(self, "s", "position_gap", "heading_gap", "curvature_jump")


class Projection(NamedTuple):
    """Nearest-point projection onto a road."""

    s: np.ndarray  #: arc length of the nearest road point [m]
    lateral_offset: np.ndarray  #: offset along the left normal, left positive [m]
    heading_error: np.ndarray | None  #: psi - road heading in [-pi, pi) [rad]

    def __repr__(self) -> str:
        return short_repr(self, "s", "lateral_offset", "heading_error")


def _scalar(a):
    a = np.asarray(a)
    return a[()]


def _query(name: str, value, unit: str = "m", bound: float = MAX_QUERY) -> np.ndarray:
    """The numbers of a query's argument as floats, or :class:`RoadQueryError` naming it.

    Real numbers only (no strings, booleans or objects), finite, with magnitude at most
    ``bound`` (:data:`MAX_QUERY`).
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):  # a ragged sequence
        raw = np.asarray(None)
    if raw.dtype.kind not in "iuf":
        raise RoadQueryError(f"{name} must be real numbers in {unit}, got {brief(value)}",
                             argument=name)
    a = raw.astype(float, copy=False)
    bad = ~(np.abs(a) <= bound)
    if bad.any():
        where = f" at index {np.argwhere(bad)[0].tolist()}" if a.ndim else ""
        raise RoadQueryError(f"{name} must be finite with magnitude <= {bound:g} {unit}, got "
                             f"{float(a[bad].flat[0])!r}{where}", argument=name)
    return a


@dataclass(frozen=True)
class Road:
    """A chain of segments from a start pose.

    Parameters
    ----------
    segments : sequence of Line, Arc, Clothoid
        At least one. Chained exactly (G0 and G1 continuous by construction).
    start : Start
        Pose of the road start.
    name : str
        Label.
    bank : Bank, optional
        The road roll phi(s) [rad] (:class:`Bank`: its sign convention and
        OpenDRIVE's ``<superelevation>``); default flat. Its records start
        before the road's end, and ``|phi| <=`` :data:`MAX_BANK`.

    Warns
    -----
    CurvatureDiscontinuityWarning
        When the curvature jumps at a join (the road is not G2, eq. 1.99's
        centre of curvature jumps, and the road cannot be followed without a
        steer step).
    """

    segments: tuple[Segment, ...]
    start: Start = Start()
    name: str = ""
    bank: Bank | None = None

    def __post_init__(self):
        try:
            segments = tuple(self.segments)
        except TypeError:
            raise RoadDefinitionError(
                f"Road: segments must be a sequence of Line, Arc, Clothoid, got {self.segments!r}"
            ) from None
        if not segments:
            raise RoadDefinitionError("Road: segments must hold at least one segment, got 0")
        for i, seg in enumerate(segments):
            if not isinstance(seg, Line | Arc | Clothoid):
                raise RoadDefinitionError(
                    f"Road: segments[{i}] must be a Line, Arc or Clothoid, got {seg!r}"
                )
        if not isinstance(self.start, Start):
            raise RoadDefinitionError(f"Road: start must be a Start, got {self.start!r}")
        if not isinstance(self.name, str):
            raise RoadDefinitionError(f"Road: name must be a str, got {self.name!r}")
        object.__setattr__(self, "segments", segments)
        total = math.fsum(g.length for g in segments)
        if total > MAX_ROAD_LENGTH:
            raise RoadDefinitionError(
                f"Road: the segments add up to {total:.6g} m, above the longest road "
                f"{MAX_ROAD_LENGTH:g} m")
        if self.bank is not None:
            self._check_bank(total)
        kmax = max(max(abs(g.curvature_start), abs(g.curvature_end)) for g in segments)
        ends = np.array([g.curvature_end for g in segments[:-1]])
        starts = np.array([g.curvature_start for g in segments[1:]])
        jumps = np.nonzero(np.abs(starts - ends) > 1e-12 + 1e-9 * kmax)[0]
        if jumps.size:
            # One warning for the road, however many joins jump.
            i = int(jumps[0])
            s_join = math.fsum(g.length for g in segments[:i + 1])
            more = f" and {jumps.size - 1:,} more joins" if jumps.size > 1 else ""
            warnings.warn(
                f"road {self.name!r}: curvature jumps at join {i} (s = {s_join:.6g} m, "
                f"segments[{i}] -> segments[{i + 1}]) from {float(ends[i])!r} 1/m to "
                f"{float(starts[i])!r} 1/m (jump {float(starts[i] - ends[i]):.6g} 1/m){more}",
                CurvatureDiscontinuityWarning,
                stacklevel=3,
            )

    def _check_bank(self, total: float) -> None:
        bank = self.bank
        if not isinstance(bank, Bank):
            raise RoadDefinitionError(f"Road: bank must be a Bank or None, got {bank!r}")
        if not bank.s[-1] < total:
            raise RoadDefinitionError(
                f"Road: bank records must start before the road's end {total:.6g} m, got "
                f"s = {bank.s[-1]!r} m")
        peak, where = bank.max_abs(total)
        if not peak <= MAX_BANK:
            raise RoadDefinitionError(
                f"Road: bank |phi| must be at most {MAX_BANK:.6g} rad (45 deg) on the road, got "
                f"{peak:.6g} rad at s = {where:.6g} m")

    # -- road roll --------------------------------------------------------
    @property
    def banked(self) -> bool:
        """The road rolls somewhere (a :class:`Bank` with a non-zero coefficient)."""
        return self.bank is not None and not self.bank.flat

    def roll(self, s):
        r"""Road roll :math:`\phi` [rad] at arc lengths ``s`` [m] (0 on a flat road).

        The sign convention is :class:`Bank`'s (positive: the road falls to
        the right); the end values are held outside ``[0, length]``.

        Examples
        --------
        >>> road = Road([Arc(100.0, 0.01)], bank=Bank.constant(-0.05))
        >>> float(road.roll(50.0))
        -0.05
        """
        s = _query("s", s)
        if self.bank is None:
            return _scalar(np.zeros(s.shape))
        return _scalar(self.bank.evaluate(s, self.length)[0])

    def roll_slope(self, s):
        r"""Slope :math:`d\phi/ds` of the road roll [rad/m] at ``s`` [m] (0 outside the road)."""
        s = _query("s", s)
        if self.bank is None:
            return _scalar(np.zeros(s.shape))
        return _scalar(self.bank.evaluate(s, self.length)[1])

    def check_flat(self, what: str, takes: str = "") -> None:
        """The one refusal of a banked road by whatever does not take road roll.

        Parameters
        ----------
        what : str
            Who refuses (``"follow_road(engine='control')"``), for the message.
        takes : str
            What does take road roll, for the message (optional).

        Raises
        ------
        OptionError
            The road is :attr:`banked`: the message names ``what``, the road,
            its largest roll and where, and ``takes``.
        """
        if not self.banked:
            return
        peak, where = self.bank.max_abs(self.length)
        also = f"; road roll is taken by {takes}" if takes else ""
        raise OptionError(
            f"{what} does not take road roll: road {self.name!r} is banked (|phi| up to "
            f"{peak:.6g} rad at s = {where:.6g} m){also}")

    # -- geometry ---------------------------------------------------------
    @cached_property
    def pieces(self) -> geometry.Pieces:
        """The road as the core's geometry pieces, one per segment (read-only arrays).

        What :mod:`lazyveh_ctrl.core.geometry` evaluates and projects on; for
        batch kernels that work on the core directly.
        """
        segs = self.segments
        pieces = geometry.chain(
            [g.length for g in segs],
            [g.curvature_start for g in segs],
            [g.curvature_end for g in segs],
            self.start.x,
            self.start.y,
            self.start.heading,
        )
        for array in pieces:
            array.setflags(write=False)
        return pieces

    @cached_property
    def length(self) -> float:
        """Total length [m]."""
        return float(sum(g.length for g in self.segments))

    @cached_property
    def joins(self) -> np.ndarray:
        """Arc lengths of the joins between segments [m], shape (n_segments - 1,)."""
        return self.pieces.s0[1:].copy()

    def segment_index(self, s):
        """Index of the segment holding arc length ``s`` [m], counted from 0.

        ``road.segments[road.segment_index(s)]`` is the segment that
        :meth:`evaluate` uses at ``s``: at a join the later one, before the
        start the first and beyond the end the last.

        Examples
        --------
        >>> road = Road([Line(50.0), Line(100.0)])
        >>> road.segment_index([0.0, 49.9, 50.0, 150.0, 200.0]).tolist()
        [0, 0, 1, 1, 1]
        """
        return _scalar(geometry.piece_index(self.pieces, _query("s", s)))

    def evaluate(self, s) -> RoadSamples:
        """Position [m], heading [rad] and curvature [1/m] at arc lengths ``s`` [m].

        Raises
        ------
        RoadQueryError
            ``s`` not real numbers, finite, within :data:`MAX_QUERY` (as for
            every query: :meth:`position`, :meth:`heading`, :meth:`curvature`,
            :meth:`center_of_curvature`, :meth:`segment_index`, :meth:`project`).
        """
        s = _query("s", s)
        x, y, th, k = geometry.evaluate(self.pieces, s)
        return RoadSamples(s, x, y, th, k)

    def position(self, s):
        r"""Position ``(x, y)`` [m] at arc lengths ``s`` [m], eqs. (1.80)-(1.81), (1.91)-(1.94)."""
        x, y, _, _ = geometry.evaluate(self.pieces, _query("s", s))
        return _scalar(x), _scalar(y)

    def heading(self, s):
        r"""Heading :math:`\theta` [rad, not wrapped] at ``s`` [m], eq. (1.84)."""
        return _scalar(geometry.evaluate(self.pieces, _query("s", s))[2])

    def curvature(self, s):
        r"""Curvature :math:`\kappa = 1/R` [1/m] at ``s`` [m], eq. (1.83)."""
        return _scalar(geometry.evaluate(self.pieces, _query("s", s))[3])

    def center_of_curvature(self, s):
        r"""Centre of curvature ``(x_O, y_O)`` [m] at ``s`` [m], eq. (1.99).

        .. math::

            X_O = X - R\sin\theta,\qquad Y_O = Y + R\cos\theta,\qquad R = 1/\kappa

        Where :math:`\kappa = 0` (lines, inflection points, the tangent
        extensions) the centre is at infinity and both coordinates are
        ``nan`` there, and only there; no warning is raised.
        """
        x, y, th, k = geometry.evaluate(self.pieces, _query("s", s))
        nz = k != 0.0
        r = np.divide(1.0, k, out=np.full(np.shape(k), np.nan), where=nz)
        return _scalar(x - r * np.sin(th)), _scalar(y + r * np.cos(th))

    def continuity(self) -> Continuity:
        """G0, G1 and G2 gaps at every join, evaluating both sides of it."""
        p = self.pieces
        n = p.s0.size
        left = np.arange(n - 1)
        s = p.s0[1:]
        xl, yl, thl, _ = geometry.evaluate(p, s, index=left)
        kl = p.kappa0[left] + p.rate[left] * p.length[left]
        xr, yr, thr, kr = geometry.evaluate(p, s, index=left + 1)
        return Continuity(
            s.copy(), np.hypot(xr - xl, yr - yl), geometry.wrap_angle(thr - thl), kr - kl
        )

    def sample(self, ds: float = 1.0) -> RoadSamples:
        """Road sampled evenly from 0 to :attr:`length`, at most ``ds`` [m] apart.

        Raises
        ------
        RoadDefinitionError
            ``ds`` not finite and > 0.
        ResultSizeError
            The samples would pass the memory limit (:meth:`check_sampling`).
        """
        ds = _real("Road.sample", "ds", ds, "m", True)
        self.check_sampling(ds, "Road.sample")
        n = max(2, int(math.ceil(self.length / ds)) + 1)
        return self.evaluate(np.linspace(0.0, self.length, n))

    def check_sampling(self, ds: float, what: str, sample_bytes: float = SAMPLE_BYTES) -> None:
        """The memory rule on sampling this road every ``ds`` [m], before anything is allocated.

        Parameters
        ----------
        ds : float
            Step along the road [m], > 0.
        what : str
            Who samples, for the message (``"the road check"``).
        sample_bytes : float
            Peak bytes per sample of the caller (default :data:`SAMPLE_BYTES`,
            :meth:`evaluate`'s).

        Raises
        ------
        ResultSizeError
            ``(length / ds + 1 + 3 joins) * sample_bytes`` passes the memory
            limit (:func:`lazyveh_ctrl.errors.check_memory`).
        """
        n = self.length / ds + 1 + 3 * (len(self.segments) - 1)
        check_memory(f"{what} on road {self.name!r}", n * sample_bytes,
                     f"{n:.3g} samples every ds = {ds:g} m over {self.length:.6g} m x "
                     f"{sample_bytes:g} B")

    def project(self, x, y, s_guess=None, psi=None, window: float = 30.0) -> Projection:
        """Nearest road point to points ``(x, y)`` [m].

        Parameters
        ----------
        x, y : array_like
            Points [m].
        s_guess : array_like, optional
            Expected arc length [m]. The search is then restricted to
            ``[s_guess - window, s_guess + window]``, which keeps it on the
            right branch where the road comes back near itself (road 2
            crosses itself): the nearest road point of that window (an end
            of the window where that is nearest; the offset is then the
            signed distance to it). Without it the whole road with its end
            tangents is searched. Exact, and the same for a point alone or
            in any batch (:func:`lazyveh_ctrl.core.geometry.project`).
        psi : array_like, optional
            Vehicle heading [rad]; gives ``heading_error``.
        window : float
            Half width of the search window [m], > 0.

        Returns
        -------
        Projection
            ``s`` [m], ``lateral_offset`` [m] (left of the road positive) and
            ``heading_error = wrap(psi - theta(s))`` in [-pi, pi) [rad], or
            ``None`` when ``psi`` is not given.

        Raises
        ------
        RoadQueryError
            ``x``, ``y``, ``s_guess`` or ``psi`` not real numbers, finite,
            within :data:`MAX_QUERY` (m or rad), or shapes that do not broadcast.
        """
        x, y = _query("x", x), _query("y", y)
        shapes = [x.shape, y.shape]
        if s_guess is not None:
            s_guess = _query("s_guess", s_guess)
            shapes.append(s_guess.shape)
        if psi is not None:
            psi = _query("psi", psi, "rad")
            shapes.append(psi.shape)
        try:
            np.broadcast_shapes(*shapes)
        except ValueError:
            raise RoadQueryError(f"x, y (and s_guess, psi) must have shapes that broadcast, got "
                                 f"{', '.join(map(str, shapes))}") from None
        if s_guess is None:
            s, d, th = geometry.project(self.pieces, x, y)
        else:
            window = _real("Road.project", "window", window, "m", True)
            s, d, th = geometry.project(self.pieces, x, y, s_guess - window, s_guess + window)
        err = None if psi is None else _scalar(geometry.wrap_angle(np.asarray(psi) - th))
        return Projection(_scalar(s), _scalar(d), err)

    # -- files ------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping, source: str = "<dict>") -> Road:
        """Road from the mapping of a TOML road file (see :meth:`from_toml`)."""
        if not isinstance(data, Mapping):
            raise RoadDefinitionError(f"{source}: a road must be a table, got {data!r}")
        unknown = set(data) - {"name", "start", "segments", "bank"}
        if unknown:
            raise RoadDefinitionError(
                f"{source}: unknown top-level key(s) {sorted(unknown)}; "
                "allowed: name, start, segments, bank"
            )
        name = data.get("name", "")
        if not isinstance(name, str):
            raise RoadDefinitionError(f"{source}: name must be a string, got {name!r}")
        start_data = data.get("start", {})
        if not isinstance(start_data, Mapping):
            raise RoadDefinitionError(f"{source}: [start] must be a table, got {start_data!r}")
        unknown = set(start_data) - {"x", "y", "heading"}
        if unknown:
            raise RoadDefinitionError(
                f"{source}: [start]: unknown key(s) {sorted(unknown)}; allowed: x, y, heading"
            )
        try:
            start = Start(**start_data)
        except RoadDefinitionError as e:
            raise RoadDefinitionError(f"{source}: [start]: {e}") from None
        segs_data = data.get("segments")
        if not isinstance(segs_data, list) or not segs_data:
            raise RoadDefinitionError(
                f"{source}: [[segments]] must hold at least one segment, got {segs_data!r}"
            )
        segments = []
        seg_banks = {}
        for i, sd in enumerate(segs_data):
            where = f"{source}: segments[{i}]"
            if not isinstance(sd, Mapping):
                raise RoadDefinitionError(f"{where}: must be a table, got {sd!r}")
            if "bank" in sd:
                seg_banks[i] = _segment_bank(where, sd["bank"])
                sd = {k: v for k, v in sd.items() if k != "bank"}
            kind = sd.get("type")
            if not isinstance(kind, str) or kind not in _SEGMENT_TYPES:
                raise RoadDefinitionError(
                    f"{where}: type must be one of {sorted(_SEGMENT_TYPES)}, got {kind!r}"
                )
            fields = _SEGMENT_FIELDS[kind]
            make = _SEGMENT_TYPES[kind]
            if kind == "arc" and "radius" in sd:  # the arc's other spelling
                if "curvature" in sd:
                    raise RoadDefinitionError(
                        f"{where} (arc): give exactly one of curvature [1/m] and radius [m], "
                        f"got both (curvature = {sd['curvature']!r}, radius = {sd['radius']!r})"
                    )
                fields = {"length": "m", "radius": "m"}
                make = Arc.from_radius
            unknown = set(sd) - set(fields) - {"type"}
            if unknown:
                also = " (or radius [m] instead of curvature)" if "curvature" in fields else ""
                raise RoadDefinitionError(
                    f"{where} ({kind}): unknown key(s) {sorted(unknown)}; "
                    f"allowed: type, {', '.join(fields)}, bank{also}"
                )
            missing = [f for f in fields if f not in sd]
            if missing:
                either = " (or radius [m])" if kind == "arc" and "curvature" in missing else ""
                raise RoadDefinitionError(
                    f"{where} ({kind}): missing field(s) {missing} "
                    f"[{', '.join(fields[f] for f in missing)}]{either}"
                )
            try:
                segments.append(make(**{f: sd[f] for f in fields}))
            except RoadDefinitionError as e:
                raise RoadDefinitionError(f"{where}: {e}") from None
        bank = _bank_from_data(source, data.get("bank"), seg_banks, segments)
        try:
            return cls(tuple(segments), start, name, bank)
        except RoadDefinitionError as e:
            if bank is None:
                raise
            raise RoadDefinitionError(f"{source}: {e}") from None

    @classmethod
    def from_toml(cls, path) -> Road:
        r"""Read a road file.

        Format (units: m, rad, 1/m)::

            name = "s-curve"
            [start]              # optional; x, y, heading default to 0
            x = 0.0
            y = 0.0
            heading = 0.0
            [[segments]]
            type = "line"        # line | arc | clothoid
            length = 50.0
            [[segments]]
            type = "clothoid"
            length = 80.0
            curvature_start = 0.0
            curvature_end = 0.01
            [[segments]]
            type = "arc"
            length = 120.0
            curvature = 0.01     # or: radius = 100.0 (m, negative turns right)
            bank = -0.05         # optional road roll [rad], or [start, end]

        A segment's optional ``bank`` is the road roll :math:`\phi` [rad]
        along it (:class:`Bank`: positive falls to the right, so a left turn
        is banked into the curve with a negative roll): one number, or
        ``[start, end]`` for a roll linear in the arc length (a
        superelevation run-off, e.g. along a clothoid); segments without it
        are flat. Instead, ``[[bank]]`` tables give OpenDRIVE's records
        (keys ``s`` [m], ``a`` [rad], ``b`` [rad/m], ``c`` [rad/m^2], ``d``
        [rad/m^3]); this is what :meth:`to_toml` writes.

        An arc takes exactly one of ``curvature`` [1/m] and ``radius`` [m],
        both signed: positive turns left, negative turns right
        (:meth:`Arc.from_radius`). Segments are counted from 0:
        ``segments[1]`` in a message is the second ``[[segments]]`` table.

        Raises
        ------
        RoadDefinitionError
            Unreadable file, invalid TOML, unknown key or type, missing or
            mistyped field, non-finite value, length <= 0 or no segments; the
            message names the file, the segment index and the field.
        """
        data = read_toml(path, "road file", RoadDefinitionError)
        return cls.from_dict(data, source=str(path))

    def to_toml(self) -> str:
        """TOML text of this road; :meth:`from_toml` reads it back exactly."""
        lines = [f"name = {json.dumps(self.name, ensure_ascii=False)}", "", "[start]"]
        lines += [
            f"x = {float(self.start.x)!r}  # m",
            f"y = {float(self.start.y)!r}  # m",
            f"heading = {float(self.start.heading)!r}  # rad",
        ]
        for seg in self.segments:
            lines += ["", "[[segments]]", f'type = "{seg.kind}"']
            for f, unit in _SEGMENT_FIELDS[seg.kind].items():
                lines.append(f"{f} = {float(getattr(seg, f))!r}  # {unit}")
        if self.bank is not None:
            units = {"s": "m", "a": "rad", "b": "rad/m", "c": "rad/m^2", "d": "rad/m^3"}
            for i in range(len(self.bank.s)):
                lines += ["", "[[bank]]"]
                lines += [f"{f} = {float(getattr(self.bank, f)[i])!r}  # {unit}"
                          for f, unit in units.items()]
        return "\n".join(lines) + "\n"

    def to_opendrive(self, path, lane_width: float = 3.5) -> Path:
        """Write this road as an OpenDRIVE 1.6 file, one driving lane each way.

        See :func:`lazyveh_ctrl.opendrive.write`; :func:`from_opendrive`
        reads it back with the same segments and start.

        Parameters
        ----------
        path : path-like
            The ``.xodr`` file.
        lane_width : float
            Width of each lane [m], > 0 (default 3.5).
        """
        from . import opendrive

        return opendrive.write(self, path, lane_width=lane_width)

    def write_toml(self, path) -> Path:
        """Write :meth:`to_toml` to ``path``; returns the path."""
        path = Path(path)
        path.write_text(self.to_toml(), encoding="utf-8")
        return path

    @classmethod
    def from_preset(cls, name: str) -> Road:
        """Shipped road by name, see :func:`presets`."""
        if name not in presets():
            raise RoadDefinitionError(f"road preset must be one of {presets()}, got {name!r}")
        return cls.from_toml(_preset_dir() / f"{name}.toml")

    def __repr__(self) -> str:
        extra = {"banked": True} if self.banked else {}
        return short_repr(self, "name", segments=len(self.segments), length=self.length, **extra)


def _segment_bank(where: str, value) -> tuple[float, float]:
    """A segment's ``bank``: one roll [rad], or ``[start, end]`` (linear along it)."""
    pair = list(value) if isinstance(value, list) else [value, value]
    if len(pair) != 2:
        raise RoadDefinitionError(
            f"{where}: bank must be a roll [rad] or [start, end] [rad], got {value!r}")
    return tuple(_real(where, "bank", v, "rad") for v in pair)


def _bank_from_data(source: str, records, seg_banks: dict, segments) -> Bank | None:
    """The road's :class:`Bank` from ``[[bank]]`` records or the segments' ``bank`` keys."""
    if records is not None and seg_banks:
        raise RoadDefinitionError(
            f"{source}: give the road roll either as [[bank]] records or as the segments' "
            f"bank keys, got both ([[bank]] and segments{sorted(seg_banks)})")
    if seg_banks:
        s0 = np.concatenate([[0.0], np.cumsum([g.length for g in segments])[:-1]])
        rows = [(float(s0[i]), *seg_banks.get(i, (0.0, 0.0)), g.length)
                for i, g in enumerate(segments)]
        return Bank(tuple(r[0] for r in rows), tuple(r[1] for r in rows),
                    tuple((r[2] - r[1]) / r[3] for r in rows), (0.0,) * len(rows),
                    (0.0,) * len(rows))
    if records is None:
        return None
    if not isinstance(records, list) or not records:
        raise RoadDefinitionError(
            f"{source}: [[bank]] must hold at least one record (s, a, b, c, d), got {records!r}")
    fields = ("s", "a", "b", "c", "d")
    for i, rec in enumerate(records):
        where = f"{source}: bank[{i}]"
        if not isinstance(rec, Mapping):
            raise RoadDefinitionError(f"{where}: must be a table, got {rec!r}")
        unknown, missing = set(rec) - set(fields), [f for f in fields if f not in rec]
        if unknown or missing:
            raise RoadDefinitionError(
                f"{where}: needs exactly the keys s [m], a [rad], b [rad/m], c [rad/m^2], "
                f"d [rad/m^3]; unknown {sorted(unknown)}, missing {missing}")
    try:
        return Bank(*(tuple(rec[f] for rec in records) for f in fields))
    except RoadDefinitionError as e:
        raise RoadDefinitionError(f"{source}: [[bank]]: {e}") from None


def from_opendrive(path, road_id=None, lane_id=None, s_range=None, *,
                   allow_gaps: bool = False) -> Road:
    """The plan view of one road (or one lane's centre line) of an OpenDRIVE file.

    ``line``, ``arc`` and ``spiral`` pieces exactly, ``paramPoly3`` and
    ``poly3`` as clothoid chains within a measured error: see
    :func:`lazyveh_ctrl.opendrive.read`, which also returns where each
    segment comes from and the error bound.

    Parameters
    ----------
    path : path-like
        The ``.xodr`` file.
    road_id : str or int, optional
        The road's ``id`` (may be left out when the file holds one road).
    lane_id : int, optional
        The lane (> 0 left, < 0 right, 0 the centre lane); default the
        reference line.
    s_range : (float, float), optional
        The part ``[s_start, s_end]`` of the reference line [m].
    allow_gaps : bool
        Chain pieces across gaps and kinks above the tolerance.
    """
    from . import opendrive

    return opendrive.read(path, road_id, lane_id, s_range, allow_gaps=allow_gaps).road


def _preset_dir():
    return files("lazyveh_ctrl") / "presets" / "roads"


def presets() -> list[str]:
    """Names of the shipped road files (``lazyveh_ctrl/presets/roads/*.toml``)."""
    return sorted(p.name[:-5] for p in _preset_dir().iterdir() if p.name.endswith(".toml"))


# -- the chapter's sample roads -----------------------------------------------
def chapter_construction(which: int) -> dict[str, float]:
    r"""Exact construction numbers of the chapter's sample road 1 or 2.

    Parameters
    ----------
    which : {1, 2}

    Returns
    -------
    dict
        Road 1, eqs. (1.85)-(1.98): ``a, R1, R2, t0, t1, t2, t3, theta1,
        theta2, X1, Y1, X2, Y2`` (clothoid end points), ``X_O1, Y_O1, X_O2,
        Y_O2`` (circle centres), ``alpha0, beta0`` and the segment lengths
        ``L_arc1, L_clothoid, L_arc2`` [m].
        Road 2, eqs. (1.100)-(1.107): ``a, R, t_end = a/(pi R), theta_end``,
        clothoid end ``X1, Y1``, circle centre ``X_O, Y_O``, circle start
        angle ``phi_0 = theta_end - pi/2``, turning angle
        ``arc_angle = 2 pi - 2 theta_end``, ``t_circle_end``, ``t_line`` and
        ``X_end = 2 X_O`` where the exit line starts on ``Y = 0``, plus
        ``L_clothoid, L_arc``.

    Notes
    -----
    Road 1: :math:`t_i = a/(\pi R_i)`, :math:`\theta_i = \pi t_i^2/2`,
    :math:`X_{Oi} = X(t_i) - R_i\sin\theta_i`,
    :math:`Y_{Oi} = Y(t_i) + R_i\cos\theta_i` (1.89)-(1.90); the circles
    (1.91)-(1.94) meet the spiral at :math:`t_i` when
    :math:`\alpha_0 = \theta_1 - \pi/2 - a t_1/R_1` and
    :math:`\beta_0 = \theta_2 - \pi/2 - a t_2/R_2`.
    Road 2 is symmetric about :math:`X = X_O`; the circle is
    :math:`X = X_O + R\cos(a(t - t_{end})/R + \phi_0)`.
    """
    pi = math.pi
    if which == 1:
        a, r1, r2, t0, t3 = 200.0, 160.0, 80.0, -1.0, 3.0
        t1, t2 = a / (pi * r1), a / (pi * r2)
        x1, y1, th1, _ = (float(v) for v in geometry.fresnel_point(a, t1))
        x2, y2, th2, _ = (float(v) for v in geometry.fresnel_point(a, t2))
        return {
            "a": a, "R1": r1, "R2": r2, "t0": t0, "t1": t1, "t2": t2, "t3": t3,
            "theta1": th1, "theta2": th2, "X1": x1, "Y1": y1, "X2": x2, "Y2": y2,
            "X_O1": x1 - r1 * math.sin(th1), "Y_O1": y1 + r1 * math.cos(th1),
            "X_O2": x2 - r2 * math.sin(th2), "Y_O2": y2 + r2 * math.cos(th2),
            "alpha0": th1 - pi / 2 - a * t1 / r1, "beta0": th2 - pi / 2 - a * t2 / r2,
            "L_arc1": a * (t1 - t0), "L_clothoid": a * (t2 - t1), "L_arc2": a * (t3 - t2),
        }  # fmt: skip
    if which == 2:
        a, r = 200.0, 100.0
        t_end = a / (pi * r)
        x1, y1, th, _ = (float(v) for v in geometry.fresnel_point(a, t_end))
        x_o = x1 - r * math.sin(th)
        arc_angle = 2.0 * pi - 2.0 * th
        t_circle_end = t_end + r * arc_angle / a
        return {
            "a": a, "R": r, "t_end": t_end, "theta_end": th, "X1": x1, "Y1": y1,
            "X_O": x_o, "Y_O": y1 + r * math.cos(th), "phi_0": th - pi / 2,
            "arc_angle": arc_angle, "t_circle_end": t_circle_end,
            "t_line": t_circle_end + t_end, "X_end": 2.0 * x_o,
            "L_clothoid": a * t_end, "L_arc": r * arc_angle,
        }  # fmt: skip
    raise RoadDefinitionError(f"chapter_construction: which must be 1 or 2, got {which!r}")


def chapter_road_1() -> Road:
    r"""Sample road 1, eqs. (1.85)-(1.98), from the exact values (see ERRATA).

    Arc :math:`R_1 = 160` m for :math:`a(t_1 - t_0)`, clothoid
    :math:`t_1 \to t_2`, arc :math:`R_2 = 80` m for :math:`a(t_3 - t_2)`,
    with :math:`a = 200` m, :math:`t_0 = -1`, :math:`t_3 = 3`. The start pose
    is found by going back along the first arc from the spiral point at
    :math:`t_1`, so that the clothoid coincides with eqs. (1.87)-(1.88).
    """
    c = chapter_construction(1)
    k1, k2 = 1.0 / c["R1"], 1.0 / c["R2"]
    back = -c["L_arc1"]
    dx, dy = geometry.piece_delta(c["theta1"], k1, 0.0, c["L_arc1"], back)
    start = Start(c["X1"] + float(dx), c["Y1"] + float(dy), c["theta1"] + k1 * back)
    segments = (Arc(c["L_arc1"], k1), Clothoid(c["L_clothoid"], k1, k2), Arc(c["L_arc2"], k2))
    return Road(segments, start, "chapter-road-1")


def chapter_road_2(exit_length: float = 200.0) -> Road:
    r"""Sample road 2, eqs. (1.100)-(1.107), from the exact values (see ERRATA).

    Clothoid :math:`0 \to 1/R` over :math:`a t_{end}`, :math:`t_{end} =
    a/(\pi R)`; circle :math:`R = 100` m turning :math:`2\pi -
    2\theta_{end}`; the mirror clothoid :math:`1/R \to 0`; a line of
    ``exit_length`` [m] on :math:`Y = 0` from :math:`X_{end} = 2 X_O`, heading
    :math:`2\pi`. Starts at the origin with heading 0. The road crosses itself.
    """
    exit_length = _real("chapter_road_2", "exit_length", exit_length, "m", True)
    c = chapter_construction(2)
    k = 1.0 / c["R"]
    segments = (
        Clothoid(c["L_clothoid"], 0.0, k),
        Arc(c["L_arc"], k),
        Clothoid(c["L_clothoid"], k, 0.0),
        Line(exit_length),
    )
    return Road(segments, Start(0.0, 0.0, 0.0), "chapter-road-2")
