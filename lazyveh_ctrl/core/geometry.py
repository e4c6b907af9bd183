r"""Exact geometry of chained line, arc and clothoid pieces (eqs. 1.80-1.84, 1.99).

Pure numpy/scipy. A road is a chain of pieces, each with a start pose
``(x0, y0, theta0)`` [m, m, rad], a start curvature ``kappa0`` [1/m], a
constant curvature rate ``rate`` [1/m^2] and a length [m]. Along a piece, at
local arc length :math:`u \in [0, L]`,

.. math::

    \kappa(u) = \kappa_0 + c u,\qquad
    \theta(u) = \theta_0 + \kappa_0 u + \tfrac{1}{2} c u^2,\qquad
    x + i y = x_0 + i y_0 + \int_0^u e^{i\theta(v)}\,dv .

Lines and arcs (``c == 0``) use the closed chord formula
:math:`u\,\mathrm{sinc}(\kappa_0 u/2)\,e^{i(\theta_0 + \kappa_0 u/2)}`, exact
and free of cancellation for any curvature including zero. Clothoids use the
Fresnel integrals of eqs. (1.80)-(1.81) after completing the square; when the
rate is so small that the Fresnel arguments become huge (round-off would then
grow like :math:`\epsilon\,\kappa/|c|`), a composite 16-point Gauss-Legendre
rule on panels of at most 3 rad heading change is used instead, which is
accurate to round-off for that smooth integrand.

Outside ``[0, length]`` the chain continues as straight lines tangent at its
ends (curvature 0 there).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.special import fresnel

from lazyveh_ctrl.core.reprs import short_repr

__all__ = [
    "FRAME_WINDOW_ROWS",
    "WINDOW",
    "Pieces",
    "chain",
    "chains",
    "evaluate",
    "evaluate_chains",
    "frame_windows",
    "fresnel_point",
    "piece_delta",
    "piece_index",
    "project",
    "project_frame",
    "project_near",
    "window_arc",
    "wrap_angle",
]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
#: Largest heading change [rad] on one Gauss-Legendre panel.
_GL_SPAN = 3.0
#: Fresnel path is used while its round-off bound stays below this many ulps
#: of the piece length.
_FRESNEL_LIMIT = 1e4


class Pieces(NamedTuple):
    """Chained pieces, one entry per piece (arrays of equal length)."""

    s0: np.ndarray  #: arc length at the piece start [m]
    x0: np.ndarray  #: start x [m]
    y0: np.ndarray  #: start y [m]
    theta0: np.ndarray  #: start heading [rad]
    kappa0: np.ndarray  #: start curvature [1/m]
    rate: np.ndarray  #: curvature rate dkappa/ds [1/m^2]
    length: np.ndarray  #: piece length [m]

    def __repr__(self) -> str:
        return short_repr(self, "length", n=len(self.length))


def wrap_angle(angle):
    """Wrap an angle [rad] to ``[-pi, pi)``."""
    return (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def fresnel_point(a, t):
    r"""Point of the chapter's Euler spiral at parameter ``t``, eqs. (1.80)-(1.84).

    Parameters
    ----------
    a : float
        Spiral scale [m].
    t : array_like
        Spiral parameter [-]; the arc length from the origin is ``s = a t``.

    Returns
    -------
    x, y, theta, kappa : ndarray
        Position [m], heading [rad] and curvature [1/m].

    Notes
    -----
    .. math::

        X = a\int_0^t \cos\tfrac{\pi u^2}{2}du,\quad
        Y = a\int_0^t \sin\tfrac{\pi u^2}{2}du,\quad
        \kappa = \frac{\pi t}{a},\quad \theta = \frac{\pi t^2}{2}
    """
    t = np.asarray(t, dtype=float)
    s_int, c_int = fresnel(t)
    return a * c_int, a * s_int, 0.5 * np.pi * t * t, np.pi * t / a


def _arc_delta(theta0, kappa0, u):
    half = 0.5 * kappa0 * u
    return u * np.sinc(half / np.pi) * np.exp(1j * (theta0 + half))


def _fresnel_delta(theta0, kappa0, rate, u):
    # theta(u) = phi + sign(c) (pi/2) tau^2 with tau = (u + kappa0/c) sqrt(|c|/pi)
    root = np.sqrt(np.abs(rate) / np.pi)
    w0 = kappa0 / rate
    s0, c0 = fresnel(w0 * root)
    s1, c1 = fresnel((u + w0) * root)
    phi = theta0 - 0.5 * kappa0 * w0
    return np.exp(1j * phi) * ((c1 - c0) + 1j * np.sign(rate) * (s1 - s0)) / root


def _quadrature_delta(theta0, kappa0, rate, u):
    span = np.max(np.abs(kappa0) * np.abs(u) + 0.5 * np.abs(rate) * u * u, initial=0.0)
    panels = max(1, int(np.ceil(span / _GL_SPAN)))
    h = u / panels
    out = np.zeros(u.shape, dtype=complex)
    for j in range(panels):
        v = h[:, None] * (j + 0.5 * (_GL_X[None, :] + 1.0))
        theta = theta0[:, None] + v * (kappa0[:, None] + 0.5 * rate[:, None] * v)
        out += 0.5 * h * (np.exp(1j * theta) @ _GL_W)
    return out


def _fresnel_is_exact(kappa0, rate, length):
    # the Fresnel path's round-off bound stays below _FRESNEL_LIMIT ulps of the length
    abs_rate = np.abs(rate)
    safe = np.where(abs_rate > 0.0, abs_rate, 1.0)
    k_max = np.maximum(np.abs(kappa0), np.abs(kappa0 + rate * length))
    bound = np.maximum(np.sqrt(np.pi / safe), k_max / safe * np.maximum(1.0, k_max * length))
    return bound <= _FRESNEL_LIMIT * np.maximum(length, 1.0)


def piece_delta(theta0, kappa0, rate, length, u, method=None):
    r"""Displacement from a piece start to local arc length ``u``, eq. (1.80)-(1.81).

    Parameters
    ----------
    theta0, kappa0, rate, length : array_like
        Start heading [rad], start curvature [1/m], curvature rate [1/m^2] and
        piece length [m] (the length only selects the numerical path).
    u : array_like
        Local arc length [m]; any sign (no tangent extension here).
    method : {None, "arc", "fresnel", "quadrature"}
        Force one path (for tests); ``None`` picks the exact one.

    Returns
    -------
    dx, dy : ndarray
        Displacement [m].
    """
    theta0, kappa0, rate, length, u = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (theta0, kappa0, rate, length, u))
    )
    shape = u.shape
    theta0, kappa0, rate, length, u = (v.ravel() for v in (theta0, kappa0, rate, length, u))
    if method is None:
        is_arc = rate == 0.0
        is_fresnel = ~is_arc & _fresnel_is_exact(kappa0, rate, length)
    else:
        is_arc = np.full(u.shape, method == "arc")
        is_fresnel = np.full(u.shape, method == "fresnel")
    is_quad = ~is_arc & ~is_fresnel
    out = np.empty(u.shape, dtype=complex)
    if is_arc.any():
        m = is_arc
        out[m] = _arc_delta(theta0[m], kappa0[m], u[m])
    if is_fresnel.any():
        m = is_fresnel
        out[m] = _fresnel_delta(theta0[m], kappa0[m], rate[m], u[m])
    if is_quad.any():
        m = is_quad
        out[m] = _quadrature_delta(theta0[m], kappa0[m], rate[m], u[m])
    return out.real.reshape(shape), out.imag.reshape(shape)


def chain(length, kappa_start, kappa_end, x0=0.0, y0=0.0, theta0=0.0) -> Pieces:
    """Chain pieces end to start exactly, from a start pose.

    Parameters
    ----------
    length, kappa_start, kappa_end : array_like, shape (n,)
        Piece lengths [m] and start/end curvatures [1/m].
    x0, y0, theta0 : float
        Start pose of the first piece [m, m, rad].

    Returns
    -------
    Pieces
    """
    return chains([(length, kappa_start, kappa_end, x0, y0, theta0)])[0]


def _is_quadrature(kappa0, rate, length):
    """The pieces :func:`piece_delta` integrates by quadrature (its panels: its batch's)."""
    return (rate != 0.0) & ~_fresnel_is_exact(kappa0, rate, length)


def chains(items) -> list[Pieces]:
    """:func:`chain` of several chains at once, each bit for bit as alone.

    ``items``: ``(length, kappa_start, kappa_end, x0, y0, theta0)`` per chain.
    The start poses are running sums, added left to right as piece by piece
    (``np.cumsum``); every piece's delta is elementwise, so all chains' line,
    arc and Fresnel pieces go through one :func:`piece_delta`, but the
    quadrature's, whose panels follow the largest turn of its batch: those
    one piece at a time, as the piece-by-piece chain did.
    """
    cols = []
    for length, k0, k1, x0, y0, theta0 in items:
        length = np.asarray(length, dtype=float)
        k0 = np.asarray(k0, dtype=float)
        k1 = np.asarray(k1, dtype=float)
        rate = np.where(k1 == k0, 0.0, (k1 - k0) / length)
        ths = np.cumsum(np.concatenate(([float(theta0)], (length * 0.5 * (k0 + k1))[:-1])))
        cols.append((length, k0, rate, ths[:length.size], float(x0), float(y0)))
    if not cols:
        return []
    length, k0, rate, ths = (np.concatenate([c[q] for c in cols]) for q in range(4))
    dx, dy = np.empty(length.size), np.empty(length.size)
    quad = _is_quadrature(k0, rate, length)
    rest = ~quad
    dx[rest], dy[rest] = piece_delta(ths[rest], k0[rest], rate[rest], length[rest],
                                     length[rest])
    for i in np.flatnonzero(quad):
        dx[i], dy[i] = (float(q) for q in piece_delta(ths[i], k0[i], rate[i], length[i],
                                                       length[i]))
    out, at = [], 0
    for ln, kk, rr, th, x0, y0 in cols:
        n = ln.size
        xs = np.cumsum(np.concatenate(([x0], dx[at:at + n - 1])))[:n]
        ys = np.cumsum(np.concatenate(([y0], dy[at:at + n - 1])))[:n]
        s0 = np.concatenate(([0.0], np.cumsum(ln)[:-1]))
        out.append(Pieces(s0, xs, ys, th, kk, rr, ln))
        at += n
    return out


def evaluate_chains(chained, s_each):
    """``x, y`` of :func:`evaluate` on several chains at once, each bit for bit as alone.

    ``chained``: a list of :class:`Pieces`; ``s_each``: the arc lengths of each
    (1-d arrays). All points but the quadrature pieces' (see :func:`chains`)
    in one :func:`evaluate`; those chain by chain.
    """
    if not chained:
        return []
    big = Pieces(*(np.concatenate(col) for col in zip(*chained, strict=True)))
    sizes = [p.length.size for p in chained]
    offsets = np.cumsum([0, *sizes[:-1]])
    s = np.concatenate([np.asarray(q, dtype=float) for q in s_each])
    index = np.concatenate([piece_index(p, q) + o for p, q, o in
                            zip(chained, s_each, offsets, strict=True)])
    owner = np.repeat(np.arange(len(chained)), [np.size(q) for q in s_each])
    quad = _is_quadrature(big.kappa0[index], big.rate[index], big.length[index])
    x, y = np.empty(s.size), np.empty(s.size)
    rest = ~quad
    x[rest], y[rest], _, _ = evaluate(big, s[rest], index=index[rest])
    for k in np.unique(owner[quad]):
        m = quad & (owner == k)
        x[m], y[m], _, _ = evaluate(big, s[m], index=index[m])
    at = np.cumsum([0, *(np.size(q) for q in s_each)])
    return [(x[at[k]:at[k + 1]], y[at[k]:at[k + 1]]) for k in range(len(chained))]


def piece_index(pieces: Pieces, s):
    """Index of the piece holding arc length ``s`` [m], counted from 0.

    At a join the later piece (right-continuous), before the start the first
    and beyond the end the last: the piece :func:`evaluate` uses.
    """
    index = np.searchsorted(pieces.s0, np.asarray(s, dtype=float), side="right") - 1
    return np.clip(index, 0, pieces.s0.size - 1)


def evaluate(pieces: Pieces, s, index=None):
    """Pose and curvature of a chain at arc lengths ``s``.

    Parameters
    ----------
    pieces : Pieces
    s : array_like
        Arc length from the chain start [m]. At a join the later piece is
        used (right-continuous); outside ``[0, total length]`` the chain
        continues along its end tangents.
    index : array_like of int, optional
        Evaluate these pieces (local ``u = s - s0[index]``, tangent
        extension past their ends) instead of the piece containing ``s``.

    Returns
    -------
    x, y, theta, kappa : ndarray
        Position [m], heading [rad, not wrapped] and curvature [1/m].
    """
    s = np.asarray(s, dtype=float)
    if index is None:
        if s.ndim == 0 and np.isfinite(s):
            return _evaluate_one(pieces, s[()])
        index = piece_index(pieces, s)
    index = np.clip(np.broadcast_to(index, s.shape), 0, pieces.s0.size - 1)
    s0, x0, y0, th0, k0, c, ln = (p[index] for p in pieces)
    u_raw = s - s0
    u = np.clip(u_raw, 0.0, ln)
    dx, dy = piece_delta(th0, k0, c, ln, u)
    theta = th0 + u * (k0 + 0.5 * c * u)
    ext = u_raw - u
    x = x0 + dx + ext * np.cos(theta)
    y = y0 + dy + ext * np.sin(theta)
    kappa = np.where(ext == 0.0, k0 + c * u, 0.0)
    return x, y, theta, kappa


def _evaluate_one(pieces, s):
    # evaluate() at one finite arc length, bitwise the same: the same operations on numpy
    # scalars (a Fresnel piece on arrays of one: numpy's complex scalar product rounds
    # otherwise than its loops), without the array path's broadcasting and masks, which
    # cost three quarters of it at one point (python-control's reference engine evaluates
    # the road at every output call of its integrator)
    i = min(max(int(np.searchsorted(pieces.s0, s, side="right")) - 1, 0), pieces.s0.size - 1)
    s0, x0, y0, th0, k0, c, ln = (p[i] for p in pieces)
    u_raw = s - s0
    u = min(max(u_raw, 0.0), ln)
    if c == 0.0:
        delta = _arc_delta(th0, k0, u)
    elif _fresnel_is_exact(k0, c, ln):
        delta = _fresnel_delta(*(np.array([q]) for q in (th0, k0, c, u)))[0]
    else:
        dx, dy = piece_delta(th0, k0, c, ln, u)
        delta = complex(dx, dy)
    theta = th0 + u * (k0 + 0.5 * c * u)
    ext = u_raw - u
    x = x0 + delta.real + ext * np.cos(theta)
    y = y0 + delta.imag + ext * np.sin(theta)
    return x, y, theta, np.asarray(k0 + c * u if ext == 0.0 else 0.0)


#: Default half width [m] of the search window of :func:`project_near` and
#: :func:`project_frame` about the expected foot point.
WINDOW = 30.0
#: Clothoids are cut into sub-pieces of at most this length [m] ...
_SUB_LENGTH = 32.0
#: ... and this heading change [rad], for :func:`project`, at most _SUB_MAX per piece.
_SUB_TURN = 0.25
_SUB_MAX = 64
#: Point-element pairs per block of :func:`project` (bounds its temporaries).
_PAIR_BLOCK = 1 << 17
#: Sub-intervals a clothoid interval of undecided convexity is cut into, and most cuts.
_SPLIT = 4
_DEPTH = 24
#: Most undecided intervals a point carries from one cut to the next.
_MAX_OPEN = 16
#: Most Newton steps on a clothoid interval.
_NEWTON_STEPS = 60
#: Curvature [1/m] below which the projection takes an arc for a line.
_LINE_KAPPA = 1e-100


class _Elements(NamedTuple):
    # the chain cut for the exact projection, in s order: the start tangent (a ray),
    # every line and arc whole, every clothoid in sub-pieces, the end tangent
    sa: np.ndarray  # start arc length [m] (-inf for the start ray)
    sb: np.ndarray  # end arc length [m] (inf for the end ray)
    piece: np.ndarray  # the piece evaluate() uses for it
    clothoid: np.ndarray  # True: a clothoid sub-piece
    base: np.ndarray  # arc length [m] of the local frame's origin: a line or arc's start
    bx: np.ndarray  # the local frame's origin [m] (a clothoid sub-piece's start)
    by: np.ndarray
    bc: np.ndarray  # cos and sin of the heading there
    bs: np.ndarray
    kappa: np.ndarray  # curvature of a line or arc [1/m]
    ex: np.ndarray  # a clothoid sub-piece's end [m] and the cos, sin of its heading
    ey: np.ndarray
    ec: np.ndarray
    es: np.ndarray


#: The last chains' elements (by identity; a chain's arrays are not changed in place).
_ELEMENTS: dict = {}


def _elements(pieces) -> _Elements:
    hit = _ELEMENTS.get(id(pieces))
    if hit is not None and hit[0] is pieces:
        return hit[1]
    el = _cut(pieces)
    if len(_ELEMENTS) >= 8:
        _ELEMENTS.pop(next(iter(_ELEMENTS)))
    _ELEMENTS[id(pieces)] = (pieces, el)
    return el


def _cut(pieces) -> _Elements:
    n = pieces.s0.size
    total = float(pieces.s0[-1] + pieces.length[-1])
    turn = np.abs(pieces.kappa0) * pieces.length + 0.5 * np.abs(pieces.rate) * pieces.length**2
    cuts = np.where(pieces.rate == 0.0, 1, np.clip(np.maximum(
        np.ceil(pieces.length / _SUB_LENGTH), np.ceil(turn / _SUB_TURN)), 1, _SUB_MAX))
    cuts = cuts.astype(int)
    j = np.arange(cuts.sum()) - np.repeat(np.cumsum(cuts) - cuts, cuts)
    m = np.repeat(cuts, cuts)
    s0, ln = np.repeat(pieces.s0, cuts), np.repeat(pieces.length, cuts)
    # a piece's last sub-piece ends where the next piece starts, to the bit
    end = np.where(j + 1 == m, np.append(pieces.s0[1:], total)[np.repeat(np.arange(n), cuts)],
                   s0 + (j + 1) / m * ln)
    sa = np.concatenate(([-np.inf], s0 + j / m * ln, [total]))
    sb = np.concatenate(([0.0], end, [np.inf]))
    piece = np.concatenate(([0], np.repeat(np.arange(n), cuts), [n - 1]))
    clothoid = np.concatenate(([False], np.repeat(pieces.rate != 0.0, cuts), [False]))
    base = np.concatenate(([0.0], np.where(clothoid[1:-1], sa[1:-1], s0), [total]))
    kappa = np.where(clothoid, 0.0, pieces.kappa0[piece])
    kappa[[0, -1]] = 0.0
    bx, by, bth, _ = evaluate(pieces, base, index=piece)
    ex, ey, eth, _ = evaluate(pieces, np.where(clothoid, sb, base), index=piece)
    return _Elements(sa, sb, piece, clothoid, base, bx, by, np.cos(bth), np.sin(bth), kappa,
                     ex, ey, np.cos(eth), np.sin(eth))


def _merge_best(best_g, best_s, pt, g, s):
    # the nearest of candidates (pt ascending) into the running best, ties to the first
    if pt.size == 0:
        return
    starts = np.flatnonzero(np.r_[True, pt[1:] != pt[:-1]])
    gmin = np.minimum.reduceat(g, starts)
    idx = np.flatnonzero(g == np.repeat(gmin, np.diff(np.r_[starts, pt.size])))
    first = idx[np.r_[True, pt[idx[1:]] != pt[idx[:-1]]]]
    p = pt[first]
    better = g[first] < best_g[p]
    best_g[p[better]] = g[first][better]
    best_s[p[better]] = s[first][better]


def _analytic(el, e, px, py, sa, sb):
    # nearest point of a line or arc over [sa, sb] in closed form: the circle's nearest
    # point when the interval holds it (g is unimodal on the circle), else an end
    c, s = el.bc[e], el.bs[e]
    dx, dy = px - el.bx[e], py - el.by[e]
    xi, eta = dx * c + dy * s, dy * c - dx * s
    k = el.kappa[e]
    ua, ub = sa - el.base[e], sb - el.base[e]

    def g(u):
        half = 0.5 * k * u
        chord = u * np.sinc(half / np.pi)
        return (xi - chord * np.cos(half)) ** 2 + (eta - chord * np.sin(half)) ** 2

    u = np.clip(xi, ua, ub)
    # below _LINE_KAPPA an arc is a line to round-off (its sagitta over 1e12 m < 1e-76 m)
    arc = np.abs(k) > _LINE_KAPPA
    if arc.any():
        ka = k[arc]
        u0 = np.arctan2(ka * xi[arc], 1.0 - ka * eta[arc]) / ka
        period = 2.0 * np.pi / np.abs(ka)
        uc = u0 + np.ceil((ua[arc] - u0) / period) * period
        inside = uc <= ub[arc]
        ga, gb = g(np.where(arc, ua, 0.0))[arc], g(np.where(arc, ub, 0.0))[arc]
        u[arc] = np.where(inside, uc, np.where(gb < ga, ub[arc], ua[arc]))
    # an end of the interval is returned as given (a window's end to the bit)
    return np.where(u == ua, sa, np.where(u == ub, sb, el.base[e] + u)), g(u)


def _ends(px, py, x, y, c, s):
    # squared distance g, slope f = g'/2 and normal offset d of points from road points
    dx, dy = x - px, y - py
    return dx * dx + dy * dy, dx * c + dy * s, dx * s - dy * c


def _convexity(pieces, piece, sa, sb, a, b):
    # -1 concave, 1 convex, 0 undecided over [sa, sb], with a = (g, f, d) at sa, b at sb.
    # g'' = 1 - kappa d; |d'| = |kappa f| <= kappa_max r and r <= (r_a + r_b + l)/2 on the
    # interval, so d lies within (d_a + d_b)/2 -+ kappa_max (r_a + r_b + l) l / 4: kappa d
    # is bilinear on that box, its extremes at the corners (sign-aware: a point on the
    # convex side gives kappa d <= 0)
    k0, c, s0 = pieces.kappa0[piece], pieces.rate[piece], pieces.s0[piece]
    ka, kb = k0 + c * (sa - s0), k0 + c * (sb - s0)
    ln = sb - sa
    ra, rb = np.sqrt(a[0]), np.sqrt(b[0])
    spread = 0.25 * np.maximum(np.abs(ka), np.abs(kb)) * (ra + rb + ln) * ln
    dm = 0.5 * (a[2] + b[2])
    c1, c2, c3, c4 = ka * (dm - spread), ka * (dm + spread), kb * (dm - spread), kb * (dm + spread)
    hi = np.maximum(np.maximum(c1, c2), np.maximum(c3, c4))
    lo = np.minimum(np.minimum(c1, c2), np.minimum(c3, c4))
    return np.where(hi < 1.0, 1, np.where(lo > 1.0, -1, 0)), 0.5 * (ra + rb - ln)


def _on_clothoid(pieces, piece, s):
    # evaluate(pieces, s, index=piece) for s on clothoid pieces, bitwise (the same
    # operations on the Fresnel path), without its dispatch
    u = np.clip(s - pieces.s0[piece], 0.0, pieces.length[piece])
    th0, k0, c = pieces.theta0[piece], pieces.kappa0[piece], pieces.rate[piece]
    fres = _fresnel_is_exact(k0, c, pieces.length[piece])
    if not fres.all():
        return evaluate(pieces, s, index=piece)
    delta = _fresnel_delta(th0, k0, c, u)
    return (pieces.x0[piece] + delta.real, pieces.y0[piece] + delta.imag,
            th0 + u * (k0 + 0.5 * c * u), k0 + c * u)


def _newton(pieces, piece, px, py, lo, hi, fa, fb, tol):
    # bracketed Newton on f over a convex interval with f(lo) < 0 < f(hi): one root
    s = lo + (hi - lo) * (fa / (fa - fb))
    lo, hi = lo.copy(), hi.copy()
    active = np.arange(s.size)
    for _ in range(_NEWTON_STEPS):
        sa = s[active]
        x, y, th, k = _on_clothoid(pieces, piece[active], sa)
        _, f, d = _ends(px[active], py[active], x, y, np.cos(th), np.sin(th))
        la = np.where(f < 0.0, sa, lo[active])
        ha = np.where(f > 0.0, sa, hi[active])
        lo[active], hi[active] = la, ha
        fp = 1.0 - k * d
        new = sa - f / np.where(fp > 0.0, fp, 1.0)
        new = np.where((fp > 0.0) & (new >= la) & (new <= ha), new, 0.5 * (la + ha))
        done = (np.abs(new - sa) <= tol) | (f == 0.0)
        s[active] = np.where(f == 0.0, sa, new)
        active = active[~done]
        if active.size == 0:
            break
    x, y, _, _ = _on_clothoid(pieces, piece, s)
    return s, (x - px) ** 2 + (y - py) ** 2


def _nearest_block(pieces, el, px, py, lo, hi, first, count, tol):
    n = px.size
    pt = np.repeat(np.arange(n), count)
    e = np.repeat(first, count) + np.arange(pt.size) - np.repeat(np.cumsum(count) - count, count)
    sa, sb = np.maximum(lo[pt], el.sa[e]), np.minimum(hi[pt], el.sb[e])
    best_g, best_s = np.full(n, np.inf), np.zeros(n)
    cl = el.clothoid[e]
    an = np.flatnonzero(~cl)
    s_an, g_an = _analytic(el, e[an], px[pt[an]], py[pt[an]], sa[an], sb[an])
    cl = np.flatnonzero(cl)
    if cl.size == 0:
        _merge_best(best_g, best_s, pt[an], g_an, s_an)
        return best_s
    # clothoid sub-pieces: their ends (a node, or the window's end inside them)
    q, ec = pt[cl], e[cl]
    sa, sb = sa[cl], sb[cl]
    wl, wh = lo[q] > el.sa[ec], hi[q] < el.sb[ec]
    ends = {}
    for name, s_end, inner, node in (("a", sa, wl, (el.bx, el.by, el.bc, el.bs)),
                                     ("b", sb, wh, (el.ex, el.ey, el.ec, el.es))):
        x, y, c, s = (v[ec] for v in node)
        i = np.flatnonzero(inner)
        if i.size:
            xi, yi, th, _ = _on_clothoid(pieces, el.piece[ec[i]], s_end[i])
            x[i], y[i], c[i], s[i] = xi, yi, np.cos(th), np.sin(th)
        ends[name] = _ends(px[q], py[q], x, y, c, s)
    # candidates in point order: every end, then the lines' and arcs' nearest points
    order = np.argsort(np.concatenate((pt[an], q, q)), kind="stable")
    _merge_best(best_g, best_s, np.concatenate((pt[an], q, q))[order],
                np.concatenate((g_an, ends["a"][0], ends["b"][0]))[order],
                np.concatenate((s_an, sa, sb))[order])
    piece = el.piece[ec]
    a, b = ends["a"], ends["b"]
    for _ in range(_DEPTH):
        # drop what cannot hold a nearer point, then decide the rest's convexity
        keep = np.flatnonzero(0.5 * (np.sqrt(a[0]) + np.sqrt(b[0]) - (sb - sa))
                              <= np.sqrt(best_g[q]))
        if keep.size < q.size:
            q, piece, sa, sb = q[keep], piece[keep], sa[keep], sb[keep]
            a, b = tuple(v[keep] for v in a), tuple(v[keep] for v in b)
        shape, _ = _convexity(pieces, piece, sa, sb, a, b)
        root = np.flatnonzero((shape == 1) & (a[1] < 0.0) & (b[1] > 0.0))
        if root.size:
            s_r, g_r = _newton(pieces, piece[root], px[q[root]], py[q[root]], sa[root],
                               sb[root], a[1][root], b[1][root], tol)
            _merge_best(best_g, best_s, q[root], g_r, s_r)
        cut = np.flatnonzero((shape == 0) & (sb > sa))
        if cut.size == 0:
            break
        if cut.size > _MAX_OPEN:
            # a point where g is flat over a long stretch (near the centre of a clothoid
            # of tiny rate) keeps every cut undecided: go on with its _MAX_OPEN intervals
            # of least lower bound (ties to the smaller s), so the work stays bounded
            lb = 0.5 * (np.sqrt(a[0][cut]) + np.sqrt(b[0][cut]) - (sb[cut] - sa[cut]))
            order = np.lexsort((sa[cut], lb, q[cut]))
            qs = q[cut][order]
            rank = np.arange(qs.size) - np.searchsorted(qs, qs, side="left")
            cut = np.sort(cut[order[rank < _MAX_OPEN]])
        # undecided: cut in _SPLIT, the new nodes are candidates too
        q, piece = np.repeat(q[cut], _SPLIT), np.repeat(piece[cut], _SPLIT)
        frac = np.tile(np.arange(_SPLIT + 1) / _SPLIT, cut.size).reshape(cut.size, -1)
        grid = sa[cut, None] + (sb[cut] - sa[cut])[:, None] * frac
        grid[:, -1] = sb[cut]
        inner = grid[:, 1:-1].ravel()
        x, y, th, _ = _on_clothoid(pieces, np.repeat(piece[::_SPLIT], _SPLIT - 1), inner)
        mid = _ends(px[q[::_SPLIT]].repeat(_SPLIT - 1), py[q[::_SPLIT]].repeat(_SPLIT - 1),
                    x, y, np.cos(th), np.sin(th))
        _merge_best(best_g, best_s, q[::_SPLIT].repeat(_SPLIT - 1), mid[0], inner)
        nodes = [np.empty((cut.size, _SPLIT + 1)) for _ in range(3)]
        for v, va, vb, vm in zip(nodes, a, b, mid, strict=True):
            v[:, 0], v[:, -1] = va[cut], vb[cut]
            v[:, 1:-1] = vm.reshape(cut.size, _SPLIT - 1)
        a = tuple(v[:, :-1].ravel() for v in nodes)
        b = tuple(v[:, 1:].ravel() for v in nodes)
        sa, sb = grid[:, :-1].ravel(), grid[:, 1:].ravel()
    return best_s


def _nearest(pieces, px, py, lo, hi):
    # arc length of the nearest point of the chain over [lo, hi], per point (see project)
    el = _elements(pieces)
    total = float(pieces.s0[-1] + pieces.length[-1])
    tol = 1e-12 * max(total, 1.0)
    first = np.searchsorted(el.sb, lo, side="left")
    count = np.searchsorted(el.sa, hi, side="right") - first
    cum = np.cumsum(count)
    s = np.empty(px.size)
    start = 0
    while start < px.size:
        done = cum[start - 1] if start else 0
        stop = max(start + 1, int(np.searchsorted(cum, done + _PAIR_BLOCK, side="right")))
        b = slice(start, stop)
        s[b] = _nearest_block(pieces, el, px[b], py[b], lo[b], hi[b], first[b], count[b], tol)
        start = stop
    return s


def project(pieces: Pieces, px, py, s_lo=None, s_hi=None):
    r"""Arc length, signed lateral offset and road heading of the nearest road point.

    Parameters
    ----------
    pieces : Pieces
    px, py : array_like
        Points [m].
    s_lo, s_hi : array_like, optional
        Per-point search window [m]: the nearest point of the chain over ``[s_lo,
        s_hi]`` (an end of the window where it is nearest). Without a window the
        whole chain with its end tangents is searched.

    Returns
    -------
    s, d, theta : ndarray
        Arc length [m] of the foot point, offset [m] along the left normal
        (left positive) and road heading there [rad].

    Notes
    -----
    The global minimum of :math:`g(s) = |P(s) - p|^2` over the window, the
    same for a point alone or in any batch (every operation is per point;
    ties go to the smaller arc length). The window is cut into the chain's
    elements: the end tangents, lines and arcs whole, clothoids in sub-pieces
    of at most 16 m and 0.25 rad.

    - On a line the foot point is the clamped orthogonal projection; on an arc
      of curvature :math:`\kappa` from the pose :math:`(P_0, \theta_0)`, with
      :math:`(\xi, \eta)` the point in that frame, the circle's nearest point
      is at :math:`\kappa u = \operatorname{atan2}(\kappa\xi, 1 - \kappa\eta)`
      (mod :math:`2\pi`), and since :math:`g` is unimodal on the circle the
      arc's nearest point is that one if the interval holds it, else an end.
    - On a clothoid interval :math:`g'' = 1 - \kappa d` (:math:`d` the offset
      along the normal) is bounded from the values at the ends: :math:`|d'| =
      |\kappa f| \le \kappa_{max} r`. Where the bound shows :math:`g` convex
      and :math:`g'` changes sign, a bracketed Newton finds the one minimum;
      where it shows :math:`g` concave, the minimum is an end; an interval
      that cannot hold a point nearer than the best so far (its points lie
      within :math:`(r_a + r_b - l)/2` of the point, an ellipse with foci at
      its ends) is dropped; the others are cut in four, up to 24 times.
    """
    px, py = np.broadcast_arrays(np.asarray(px, dtype=float), np.asarray(py, dtype=float))
    shape = px.shape
    px, py = px.ravel(), py.ravel()
    if s_lo is None:
        lo, hi = np.full(px.size, -np.inf), np.full(px.size, np.inf)
    else:
        lo = np.broadcast_to(np.asarray(s_lo, dtype=float), shape).ravel()
        hi = np.broadcast_to(np.asarray(s_hi, dtype=float), shape).ravel()
    s = _nearest(pieces, px, py, lo, hi)
    x, y, th, _ = evaluate(pieces, s)
    d = (py - y) * np.cos(th) - (px - x) * np.sin(th)
    # at a window's end the foot point is no normal foot: the offset is the distance
    end = (s == lo) | (s == hi)
    if end.any():
        d[end] = np.where(d[end] < 0.0, -1.0, 1.0) * np.hypot(px[end] - x[end], py[end] - y[end])
    return s.reshape(shape), d.reshape(shape), th.reshape(shape)


class _Curve:
    # theta(u) = kappa u + rate u^2/2 from a frame's origin (heading 0), per point: a line
    # or arc by its chord, a clothoid by the Fresnel integrals after completing the
    # square (as _fresnel_delta), their constant part computed once
    def __init__(self, kappa, rate):
        self.kappa, self.rate = kappa, rate
        self.cl = np.flatnonzero(rate != 0.0)
        self.li = np.flatnonzero(rate == 0.0)
        kc, c = kappa[self.cl], rate[self.cl]
        self.root = np.sqrt(np.abs(c) / np.pi)
        self.w0 = kc / c
        self.s0, self.c0 = fresnel(self.w0 * self.root)
        phi = -0.5 * kc * self.w0
        self.rc, self.rs = np.cos(phi) / self.root, np.sin(phi) / self.root
        self.sg = np.sign(c)
        self.at = np.full(kappa.size, -1)
        self.at[self.cl] = np.arange(self.cl.size)

    def point(self, u, i=None):
        # x, y, theta at u, for the points i (all when None)
        kappa, rate = (self.kappa, self.rate) if i is None else (self.kappa[i], self.rate[i])
        th = u * (kappa + 0.5 * rate * u)
        x, y = np.empty(u.shape), np.empty(u.shape)
        at = self.at if i is None else self.at[i]
        j = np.flatnonzero(at < 0)
        if j.size:
            uj = u if j.size == u.size else u[j]
            half = 0.5 * (kappa if j.size == u.size else kappa[j]) * uj
            sh = np.sin(half)
            zero = half == 0.0
            chord = uj * np.where(zero, 1.0, sh / np.where(zero, 1.0, half))
            x[j], y[j] = chord * np.cos(half), chord * sh
        j = np.flatnonzero(at >= 0)
        if j.size:
            k = at[j] if j.size < self.cl.size else slice(None)
            uj = u if j.size == u.size else u[j]
            s1, c1 = fresnel((uj + self.w0[k]) * self.root[k])
            dc, ds = c1 - self.c0[k], self.sg[k] * (s1 - self.s0[k])
            x[j] = self.rc[k] * dc - self.rs[k] * ds
            y[j] = self.rs[k] * dc + self.rc[k] * ds
        return x, y, th

    def end(self, u):
        x, y, th = self.point(u)
        return x, y, np.cos(th), np.sin(th)


def _curve_convexity(ka, kb, ln, a, b):
    # _convexity's test with the curvatures at the ends given: -1 concave, 1 convex, 0
    ra, rb = np.sqrt(a[0]), np.sqrt(b[0])
    spread = 0.25 * np.maximum(np.abs(ka), np.abs(kb)) * (ra + rb + ln) * ln
    dm = 0.5 * (a[2] + b[2])
    c1, c2, c3, c4 = ka * (dm - spread), ka * (dm + spread), kb * (dm - spread), kb * (dm + spread)
    hi = np.maximum(np.maximum(c1, c2), np.maximum(c3, c4))
    lo = np.minimum(np.minimum(c1, c2), np.minimum(c3, c4))
    return np.where(hi < 1.0, 1, np.where(lo > 1.0, -1, 0))


def _nearest_on_curve(ex, ey, curve, ua, ub, tol):
    # u of the nearest point to (ex, ey) of theta(u) = kappa u + rate u^2/2 over [ua, ub]
    # (ua <= 0 <= ub; a line or arc turning less than pi each side): a line or arc in
    # closed form; a clothoid by its convexity from the ends: convex, the one minimum by
    # bracketed Newton (or an end); concave, an end; undecided, nan
    kappa, rate = curve.kappa, curve.rate
    a = _ends(ex, ey, *curve.end(ua))
    b = _ends(ex, ey, *curve.end(ub))
    u = np.where(b[0] < a[0], ub, ua)
    cl = rate != 0.0
    i = np.flatnonzero(~cl & (np.abs(kappa) > _LINE_KAPPA))
    if i.size:
        uc = np.arctan2(kappa[i] * ex[i], 1.0 - kappa[i] * ey[i]) / kappa[i]
        u[i] = np.where((uc >= ua[i]) & (uc <= ub[i]), uc, u[i])
    i = np.flatnonzero(~cl & (np.abs(kappa) <= _LINE_KAPPA))
    u[i] = np.clip(ex[i], ua[i], ub[i])
    if not cl.any():
        return u
    shape = _curve_convexity(kappa + rate * ua, kappa + rate * ub, ub - ua, a, b)
    u[cl & (shape == 0)] = np.nan
    i = np.flatnonzero(cl & (shape == 1) & (a[1] < 0.0) & (b[1] > 0.0))
    lo, hi = ua[i].copy(), ub[i].copy()
    ur = lo + (hi - lo) * (a[1][i] / (a[1][i] - b[1][i]))
    active = np.arange(i.size)
    for _ in range(_NEWTON_STEPS):
        if active.size == 0:
            break
        uu, ia = ur[active], i[active]
        x, y, th = curve.point(uu, ia)
        _, f, d = _ends(ex[ia], ey[ia], x, y, np.cos(th), np.sin(th))
        la = np.where(f < 0.0, uu, lo[active])
        ha = np.where(f > 0.0, uu, hi[active])
        lo[active], hi[active] = la, ha
        fp = 1.0 - (kappa[ia] + rate[ia] * uu) * d
        new = uu - f / np.where(fp > 0.0, fp, 1.0)
        new = np.where((fp > 0.0) & (new >= la) & (new <= ha), new, 0.5 * (la + ha))
        done = (np.abs(new - uu) <= tol) | (f == 0.0)
        ur[active] = np.where(f == 0.0, uu, new)
        active = active[~done]
    u[i] = ur
    return u


def _one_arc(el, lo, hi, window):
    # the first and last elements of the windows [lo, hi], and where they are one line or
    # arc turning less than half a circle over the window (project_frame's closed form)
    e = np.searchsorted(el.sb, lo, side="left")
    e_hi = np.searchsorted(el.sa, hi, side="right") - 1
    return e, e_hi, (e == e_hi) & ~el.clothoid[e] & (np.abs(el.kappa[e]) * window < 0.5 * np.pi)


def window_arc(pieces: Pieces, s_ref, window=WINDOW) -> np.ndarray:
    r"""Curvature of each window :math:`s_{ref} \mp w` that :func:`project_frame` solves exactly.

    Parameters
    ----------
    pieces : Pieces
    s_ref : array_like
        Arc lengths of the windows' centres [m].
    window : float
        Half width of the windows [m].

    Returns
    -------
    ndarray
        The curvature [1/m] of the one line or arc (or end tangent) that holds
        each window and turns less than half a circle over it, nan where the
        window holds a join or a clothoid (there :func:`project_frame` takes
        its general path).

    Examples
    --------
    >>> line = chain([100.0], [0.0], [0.0])
    >>> window_arc(line, [50.0]).tolist()
    [0.0]
    """
    s_ref = np.asarray(s_ref, dtype=float)
    window = float(window)
    el = _elements(pieces)
    e, _, one = _one_arc(el, s_ref - window, s_ref + window, window)
    return np.where(one, el.kappa[e], np.nan)


#: Rows of :func:`frame_windows`' table, in order.
FRAME_WINDOW_ROWS = (
    "kind", "lo", "hi", "s_ref", "s_join", "a_side",
    # s_ref's part: u in [ua, ub] of theta(u) = kappa u + rate u^2/2 in the frame at s_ref,
    # its ends' x, y, cos, sin
    "ua1", "ub1", "kappa1", "rate1", "ax1", "ay1", "ac1", "as1", "bx1", "by1", "bc1", "bs1",
    # the join's pose in that frame, and the other part in the frame at the join, with the
    # cos and sin of the road's heading at its ends in s_ref's frame
    "xj", "yj", "cj", "sj", "tj",
    "ua2", "ub2", "kappa2", "rate2", "ax2", "ay2", "ac2", "as2", "bx2", "by2", "bc2", "bs2",
    "pa_c", "pa_s", "pb_c", "pb_s",
    # each part's clothoid from the Fresnel integrals (_Curve's constants; nan on a line or
    # arc), and the Newton steps' tolerance [m]
    "root1", "w01", "fs1", "fc1", "rc1", "rs1", "sg1",
    "root2", "w02", "fs2", "fc2", "rc2", "rs2", "sg2", "tol",
)


def _curve_rows(curve, suffix):
    # _Curve's clothoid constants, one entry per window (nan on a line or arc)
    rows = {}
    for name, attr in (("root", "root"), ("w0", "w0"), ("fs", "s0"), ("fc", "c0"),
                       ("rc", "rc"), ("rs", "rs"), ("sg", "sg")):
        full = np.full(curve.kappa.size, np.nan)
        full[curve.cl] = getattr(curve, attr)
        rows[name + suffix] = full
    return rows


def _two_piece_windows(pieces: Pieces, el, e, e_hi, one, window: float):
    """The windows of :func:`project_frame` (and :func:`frame_windows`) over two pieces.

    The windows that are not one line or arc (``~one``) and lie on at most two
    pieces, the end tangents counting as pieces -1 and n, each a line, an arc
    turning less than pi over the window or a clothoid whose Fresnel path is
    exact. Returns the road's length, the pieces at the windows' two ends
    (``virt``, ``virt_hi``, shifted by one into the padded per-piece arrays
    ``kv``, ``cv``, ``s0v``: curvature, rate, start), the selection ``sel`` of
    the windows ``~one`` and those windows' indices ``two``.
    """
    n = pieces.s0.size
    total = float(pieces.s0[-1] + pieces.length[-1])
    other = np.flatnonzero(~one)
    e_o, e_ho = e[other], e_hi[other]
    virt = np.where(e_o == 0, -1, np.where(e_o == el.sa.size - 1, n, el.piece[e_o]))
    virt_hi = np.where(e_ho == 0, -1, np.where(e_ho == el.sa.size - 1, n, el.piece[e_ho]))
    kv = np.concatenate(([0.0], pieces.kappa0, [0.0]))
    cv = np.concatenate(([0.0], pieces.rate, [0.0]))
    s0v = np.concatenate(([0.0], pieces.s0, [total]))
    okv = (cv == 0.0) & (np.abs(kv) * 2.0 * window < np.pi)
    okv[1:-1] |= (cv[1:-1] != 0.0) & _fresnel_is_exact(pieces.kappa0, pieces.rate,
                                                        pieces.length)
    sel = np.flatnonzero((virt_hi - virt <= 1) & okv[virt + 1] & okv[virt_hi + 1])
    two = other[sel]
    return total, virt, virt_hi, kv, cv, s0v, sel, two


def frame_windows(pieces: Pieces, s_ref, window=WINDOW) -> np.ndarray:
    r"""The windows :math:`s_{ref} \mp w` of :func:`project_frame`, one column each.

    What :func:`project_frame` computes for a window before it looks at the
    points: whether it is one line or arc (``kind`` 0: its curvature in
    ``kappa1``), at most two pieces each solved in a frame of its own (``kind``
    1), or neither (``kind`` 2); for ``kind`` 1 each part's curve and the
    poses at its ends (with the same functions as :func:`project_frame`, so
    the same numbers). A compiled kernel projects its points on them
    (``core/_closedloop_numba.py``); ``tests/test_accel.py`` checks it against
    :func:`project_frame`.

    Parameters
    ----------
    pieces : Pieces
    s_ref : array_like, shape (n,)
        Arc lengths of the windows' centres [m].
    window : float
        Half width of the windows [m].

    Returns
    -------
    ndarray, shape (len(FRAME_WINDOW_ROWS), n)
        The rows of :data:`FRAME_WINDOW_ROWS` (nan where they do not apply;
        ``s_join`` inf without a join).
    """
    sr_all = np.atleast_1d(np.asarray(s_ref, dtype=float))
    window = float(window)
    rows = {k: i for i, k in enumerate(FRAME_WINDOW_ROWS)}
    out = np.full((len(FRAME_WINDOW_ROWS), sr_all.size), np.nan)
    el = _elements(pieces)
    lo_all, hi_all = sr_all - window, sr_all + window
    e, e_hi, one = _one_arc(el, lo_all, hi_all, window)
    out[rows["kind"]] = 2.0
    out[rows["kind"], one] = 0.0
    out[rows["kappa1"], one] = el.kappa[e[one]]
    total, virt, virt_hi, kv, cv, s0v, sel, two = _two_piece_windows(pieces, el, e, e_hi,
                                                                      one, window)
    if two.size == 0:
        return out
    # project_frame's two-piece path, its per-window half
    va, vb, sr = virt[sel], virt_hi[sel], sr_all[two]
    lo, hi = lo_all[two], hi_all[two]
    s_j = np.where(va == vb, np.inf, s0v[vb + 1])
    own = np.where(sr < s_j, va, vb) + 1
    k_own = kv[own] + cv[own] * (sr - s0v[own])
    a_side = sr < s_j
    ua = np.where(a_side, -window, np.minimum(s_j - sr, 0.0))
    ub = np.where(a_side, np.minimum(s_j - sr, window), window)
    c_own = _Curve(k_own, cv[own])
    put = {"kind": np.ones(two.size), "lo": lo, "hi": hi, "s_ref": sr, "s_join": s_j,
           "a_side": a_side.astype(float), "ua1": ua, "ub1": ub, "kappa1": k_own,
           "rate1": cv[own]}
    put.update(zip(("ax1", "ay1", "ac1", "as1"), c_own.end(ua), strict=True))
    put.update(zip(("bx1", "by1", "bc1", "bs1"), c_own.end(ub), strict=True))
    put.update(_curve_rows(c_own, "1"))
    put["tol"] = np.full(two.size, 1e-12 * max(total, 1.0))
    j = np.flatnonzero(np.isfinite(s_j))
    if j.size:
        jo = np.where(a_side[j], vb[j], va[j]) + 1
        xj, yj, tj = c_own.point(s_j[j] - sr[j], j)
        k_oth = kv[jo] + cv[jo] * (s_j[j] - s0v[jo])
        ua2 = np.where(a_side[j], 0.0, lo[j] - s_j[j])
        ub2 = np.where(a_side[j], hi[j] - s_j[j], 0.0)
        c_oth = _Curve(k_oth, cv[jo])
        ends = (c_oth.end(ua2), c_oth.end(ub2))
        phi = [tj + c_oth.point(u)[2] for u in (ua2, ub2)]
        more = {"xj": xj, "yj": yj, "cj": np.cos(tj), "sj": np.sin(tj), "tj": tj,
                "ua2": ua2, "ub2": ub2, "kappa2": k_oth, "rate2": cv[jo],
                "pa_c": np.cos(phi[0]), "pa_s": np.sin(phi[0]),
                "pb_c": np.cos(phi[1]), "pb_s": np.sin(phi[1])}
        more.update(zip(("ax2", "ay2", "ac2", "as2"), ends[0], strict=True))
        more.update(zip(("bx2", "by2", "bc2", "bs2"), ends[1], strict=True))
        more.update(_curve_rows(c_oth, "2"))
        for k, v in more.items():
            full = np.full(two.size, np.nan)
            full[j] = v
            put[k] = full
    for k, v in put.items():
        out[rows[k], two] = v
    return out


def project_frame(pieces: Pieces, s_ref, e_x, e_y, window=WINDOW, frame=None):
    r""":func:`project` of points given in the road frame at ``s_ref``, window ``s_ref -+ window``.

    Parameters
    ----------
    pieces : Pieces
    s_ref : array_like
        Arc length [m] of the frame's origin, broadcast against the points.
    e_x, e_y : array_like
        The points along and left of the road's tangent at ``s_ref`` [m].
    window : float
        Half width of the search window [m].
    frame : tuple of array_like, optional
        ``(x, y, theta)`` of the road at ``s_ref`` as :func:`evaluate` gives
        them (computed when not given; only where the window holds a join or
        a clothoid).

    Returns
    -------
    s, d, theta : ndarray
        As :func:`project`: the nearest road point of the window.

    Notes
    -----
    Where the window lies in one line or arc of curvature :math:`\kappa`
    (or an end tangent), the closed form of :func:`project` in the frame at
    ``s_ref``, with no evaluation of the road: the arc is :math:`\sigma
    \mapsto (\sin\kappa\sigma, 1 - \cos\kappa\sigma)/\kappa`, its nearest point
    to :math:`(e_x, e_y)` at :math:`\kappa\sigma^* = \operatorname{atan2}(\kappa e_x,
    1 - \kappa e_y)`, that one if :math:`|\sigma^*| \le w`, else the window's end
    on the side of :math:`e_x`. Where it lies on at most two pieces (the end
    tangents count), each part is solved in a frame of its own (at ``s_ref``
    on its piece, at the join on the other): a line or arc in closed form, a
    clothoid :math:`\theta(\sigma) = \kappa\sigma + c\sigma^2/2` from the Fresnel
    integrals with :func:`project`'s convexity bound on the whole part (a
    bracketed Newton where convex, an end where concave), and the nearer
    part wins. The rest (an undecided clothoid part, three pieces, a tight
    loop) is placed in the plane and projected by :func:`project`.
    """
    s_ref, e_x, e_y = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (s_ref, e_x, e_y)))
    shape = e_x.shape
    s_ref, e_x, e_y = s_ref.ravel(), e_x.ravel(), e_y.ravel()
    window = float(window)
    el = _elements(pieces)
    lo, hi = s_ref - window, s_ref + window
    e, e_hi, one = _one_arc(el, lo, hi, window)
    s, d, th = np.empty(e_x.size), np.empty(e_x.size), np.empty(e_x.size)
    if frame is not None:
        frame = [np.broadcast_to(np.asarray(v, dtype=float), shape).ravel() for v in frame]
    # else the window over at most two pieces (the end tangents count as pieces -1 and n),
    # each solved in a frame of its own: at s_ref on s_ref's piece, at the join on the
    # other; a clothoid on its Fresnel path, a line or arc turning less than pi each side
    total, virt, virt_hi, kv, cv, s0v, sel, two = _two_piece_windows(pieces, el, e, e_hi,
                                                                      one, window)
    u_sp = np.full(e_x.size, np.nan)
    if two.size:
        tol = 1e-12 * max(total, 1.0)
        va, vb, sr, ex, ey = virt[sel], virt_hi[sel], s_ref[two], e_x[two], e_y[two]
        s_j = np.where(va == vb, np.inf, s0v[vb + 1])  # the join (none: inf)
        own = np.where(sr < s_j, va, vb) + 1
        k_own = kv[own] + cv[own] * (sr - s0v[own])
        w_lo, w_hi = np.full(two.size, -window), np.full(two.size, window)
        # s_ref's part
        a_side = sr < s_j
        ua = np.where(a_side, w_lo, np.minimum(s_j - sr, 0.0))
        ub = np.where(a_side, np.minimum(s_j - sr, window), w_hi)
        c_own = _Curve(k_own, cv[own])
        u1 = _nearest_on_curve(ex, ey, c_own, ua, ub, tol)
        x1, y1, t1 = c_own.point(np.where(np.isnan(u1), 0.0, u1))
        g1 = (x1 - ex) ** 2 + (y1 - ey) ** 2
        s1 = np.where(u1 == -window, lo[two], np.where(u1 == window, hi[two], sr + u1))
        u_sp[two], phi, x_f, y_f = u1, t1, x1, y1
        s_f = s1
        j = np.flatnonzero(np.isfinite(s_j))
        if j.size:
            # the other part, in the frame at the join
            jo = np.where(a_side[j], vb[j], va[j]) + 1
            xj, yj, tj = c_own.point(s_j[j] - sr[j], j)
            cj, sj = np.cos(tj), np.sin(tj)
            qx = (ex[j] - xj) * cj + (ey[j] - yj) * sj
            qy = (ey[j] - yj) * cj - (ex[j] - xj) * sj
            k_oth = kv[jo] + cv[jo] * (s_j[j] - s0v[jo])
            ua2 = np.where(a_side[j], 0.0, lo[two][j] - s_j[j])
            ub2 = np.where(a_side[j], hi[two][j] - s_j[j], 0.0)
            c_oth = _Curve(k_oth, cv[jo])
            u2 = _nearest_on_curve(qx, qy, c_oth, ua2, ub2, tol)
            x2, y2, t2 = c_oth.point(np.where(np.isnan(u2), 0.0, u2))
            g2 = (x2 - qx) ** 2 + (y2 - qy) ** 2
            # the nearer part; a tie to the smaller s
            better = (g2 < g1[j]) | ((g2 == g1[j]) & ~a_side[j])
            better &= np.isfinite(u1[j])
            m = j[better]
            b2 = np.flatnonzero(better)
            s2 = np.where(u2 == ua2, np.where(a_side[j], s_j[j], lo[two][j]),
                          np.where(u2 == ub2, np.where(a_side[j], hi[two][j], s_j[j]),
                                   s_j[j] + u2))
            s_f[m] = s2[b2]
            phi[m] = tj[b2] + t2[b2]
            # the foot in s_ref's frame
            x_f[m] = xj[b2] + x2[b2] * cj[b2] - y2[b2] * sj[b2]
            y_f[m] = yj[b2] + x2[b2] * sj[b2] + y2[b2] * cj[b2]
            u_sp[two[j]] = np.where(np.isnan(u2), np.nan, u_sp[two[j]])
        g_f, _, d_f = _ends(ex, ey, x_f, y_f, np.cos(phi), np.sin(phi))
        end = (s_f == lo[two]) | (s_f == hi[two])
        d_f[end] = np.where(d_f[end] < 0.0, -1.0, 1.0) * np.sqrt(g_f[end])
        th0 = evaluate(pieces, sr)[2] if frame is None else frame[2][two]
        s[two], d[two], th[two] = s_f, d_f, th0 + phi
    rest = np.flatnonzero(~one & np.isnan(u_sp))
    if rest.size:
        sr = s_ref[rest]
        if frame is None:
            x0, y0, th0, _ = evaluate(pieces, sr)
        else:
            x0, y0, th0 = (v[rest] for v in frame)
        c, sn = np.cos(th0), np.sin(th0)
        ex, ey = e_x[rest], e_y[rest]
        s[rest], d[rest], th[rest] = project(pieces, x0 + ex * c - ey * sn, y0 + ex * sn + ey * c,
                                             sr - window, sr + window)
    fast = np.flatnonzero(one)
    if fast.size == 0:
        return s.reshape(shape), d.reshape(shape), th.reshape(shape)
    if fast.size == e_x.size:
        fast = slice(None)
    ex, ey, sr, k = e_x[fast], e_y[fast], s_ref[fast], el.kappa[e[fast]]
    if frame is None:
        th0 = evaluate(pieces, sr)[2]
    else:
        th0 = frame[2][fast]
    # the circle's nearest point if the window holds it, else the window's end nearer to
    # it: the ends at -+window are (-+sin(kappa w), 1 - cos(kappa w))/kappa, so the end on
    # the side of e_x (a tie to the smaller s); a line (kappa = 0) the same with u = e_x.
    # Chord: u (sin(h)/h) (cos h, sin h), h = kappa u / 2
    arc = np.abs(k) > _LINE_KAPPA
    k_safe = np.where(arc, k, 1.0)
    u = np.where(arc, np.arctan2(k * ex, 1.0 - k * ey) / k_safe, ex)
    u = np.where(np.abs(u) <= window, u, np.where(ex > 0.0, window, -window))
    half = 0.5 * k * u
    sh, ch = np.sin(half), np.cos(half)
    ratio = np.where(half == 0.0, 1.0, sh / np.where(half == 0.0, 1.0, half))
    cx, cy = u * ratio * ch, u * ratio * sh
    sin, cos, phi = 2.0 * sh * ch, 1.0 - 2.0 * sh * sh, 2.0 * half
    dx, dy = ex - cx, ey - cy
    dd = dy * cos - dx * sin
    end = np.flatnonzero(np.abs(u) == window)
    if end.size:
        dd[end] = np.where(dd[end] < 0.0, -1.0, 1.0) * np.hypot(dx[end], dy[end])
    s[fast] = np.where(u == window, hi[fast], np.where(u == -window, lo[fast], sr + u))
    d[fast], th[fast] = dd, th0 + phi
    return s.reshape(shape), d.reshape(shape), th.reshape(shape)


#: Points per block of :func:`project_near` (bounds its temporaries).
_NEAR_BLOCK = 1 << 17


def _near_block(pieces, px, py, s_guess, window, kappa_max, iterations):
    total = float(pieces.s0[-1] + pieces.length[-1])
    tol = 1e-12 * max(total, 1.0)
    s = s_guess.copy()
    lo, hi = s_guess - window, s_guess + window
    # a foot point within the window is within the window of the guess's road point, so
    # |d| >= r - window there: a point with (r + window) kappa_max >= 1 cannot pass the
    # convexity test below, and goes to the exact search at once
    x0, y0, th0, _ = evaluate(pieces, s)
    ran = np.flatnonzero((np.hypot(px - x0, py - y0) + window) * kappa_max < 1.0)
    active = ran
    converged = np.zeros(px.size, dtype=bool)
    for _ in range(iterations):
        if active.size == 0:
            break
        sa, pxa, pya = s[active], px[active], py[active]
        x, y, th, k = evaluate(pieces, sa)
        cos, sin = np.cos(th), np.sin(th)
        f = (x - pxa) * cos + (y - pya) * sin
        d = (pya - y) * cos - (pxa - x) * sin
        fp = 1.0 - k * d
        la = np.where(f < 0.0, sa, lo[active])
        ha = np.where(f > 0.0, sa, hi[active])
        lo[active], hi[active] = la, ha
        new = sa - f / np.where(fp > 0.0, fp, 1.0)
        new = np.where((fp > 0.0) & (new >= la) & (new <= ha), new, 0.5 * (la + ha))
        done = np.abs(new - sa) <= tol
        s[active] = new
        converged[active[done]] = True
        active = active[~done]
    d, th = np.empty(px.size), np.empty(px.size)
    x, y, th[ran], _ = evaluate(pieces, s[ran])
    d[ran] = (py[ran] - y) * np.cos(th[ran]) - (px[ran] - x) * np.sin(th[ran])
    # The squared distance g(s) = |P(s) - p|^2 / 2 has g'' = 1 - kappa (p - P).N >=
    # 1 - kappa_max |p - P(s)|, and |p - P(s)| <= |d| + 2 window over the window: below
    # that bound g is strictly convex there and the Newton root is the window's minimum.
    ok = np.zeros(px.size, dtype=bool)
    ok[ran] = converged[ran] & (np.abs(s[ran] - s_guess[ran]) < window - 1e-6) \
        & ((np.abs(d[ran]) + 2.0 * window) * kappa_max < 1.0)
    bad = np.flatnonzero(~ok)
    if bad.size:
        # the exact search, from the points' offsets in the road frame at the guess
        c, sn = np.cos(th0[bad]), np.sin(th0[bad])
        dx, dy = px[bad] - x0[bad], py[bad] - y0[bad]
        s[bad], d[bad], th[bad] = project_frame(
            pieces, s_guess[bad], dx * c + dy * sn, dy * c - dx * sn, window,
            frame=(x0[bad], y0[bad], th0[bad]))
    return s, d, th


def project_near(pieces: Pieces, px, py, s_guess, window=WINDOW, iterations=50):
    r"""Nearest road point to points near an expected arc length, by Newton steps.

    Parameters
    ----------
    pieces : Pieces
    px, py : array_like
        Points [m].
    s_guess : array_like
        Expected arc length of the foot point [m], broadcast against the
        points; the foot point is searched in ``[s_guess - window, s_guess +
        window]``.
    window : float
        Half width of the search window [m].
    iterations : int
        Most Newton steps.

    Returns
    -------
    s, d, theta : ndarray
        As :func:`project` with the window ``s_guess -+ window``.

    Notes
    -----
    Safeguarded Newton on :math:`f(s) = (P(s) - p)\cdot T(s)`, :math:`f'(s) =
    1 - \kappa d`, on the exact geometry of :func:`evaluate`, starting from
    ``s_guess`` and bisecting inside the bracket of the window where a step
    leaves it (joins, where :math:`\kappa` jumps, only change :math:`f'`).
    Memory is O(n) in the number of points (blocks of a fixed size). Where
    :math:`(|d| + 2w)\kappa_{max} < 1` (:math:`w` the window) the squared
    distance is strictly convex over the window, so the root is the window's
    nearest point, the one :func:`project` finds; a point that does not meet
    this, does not converge or leaves the window is projected by the exact
    search of :func:`project_frame` instead (at once where :math:`(r + w)\kappa_{max}
    \ge 1`, :math:`r` the distance to the guess's road point: its foot point
    could not pass the test).
    """
    px, py, sg = np.broadcast_arrays(np.asarray(px, dtype=float), np.asarray(py, dtype=float),
                                     np.asarray(s_guess, dtype=float))
    shape = px.shape
    px, py, sg = px.ravel(), py.ravel(), sg.ravel()
    window = float(window)
    k_end = pieces.kappa0 + pieces.rate * pieces.length
    kappa_max = float(max(np.max(np.abs(pieces.kappa0)), np.max(np.abs(k_end))))
    s, d, th = np.empty(px.size), np.empty(px.size), np.empty(px.size)
    for i in range(0, px.size, _NEAR_BLOCK):
        sl = slice(i, i + _NEAR_BLOCK)
        s[sl], d[sl], th[sl] = _near_block(pieces, px[sl], py[sl], sg[sl], window, kappa_max,
                                           iterations)
    return s.reshape(shape), d.reshape(shape), th.reshape(shape)
