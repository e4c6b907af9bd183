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
    "Pieces",
    "chain",
    "evaluate",
    "fresnel_point",
    "piece_delta",
    "piece_index",
    "project",
    "project_near",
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
    length = np.asarray(length, dtype=float)
    k0 = np.asarray(kappa_start, dtype=float)
    k1 = np.asarray(kappa_end, dtype=float)
    rate = np.where(k1 == k0, 0.0, (k1 - k0) / length)
    n = length.size
    xs, ys, ths = np.empty(n), np.empty(n), np.empty(n)
    x, y, th = float(x0), float(y0), float(theta0)
    for i in range(n):
        xs[i], ys[i], ths[i] = x, y, th
        dx, dy = piece_delta(th, k0[i], rate[i], length[i], length[i])
        x, y = x + float(dx), y + float(dy)
        th = th + length[i] * 0.5 * (k0[i] + k1[i])
    s0 = np.concatenate(([0.0], np.cumsum(length)[:-1]))
    return Pieces(s0, xs, ys, ths, k0, rate, length)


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


def _refine(pieces, px, py, s, lo, hi, iterations=40):
    # Safeguarded Newton on f(s) = (P(s) - p) . T(s); f'(s) = 1 - kappa d.
    lo, hi = lo.copy(), hi.copy()
    total = float(pieces.s0[-1] + pieces.length[-1])
    tol = 1e-12 * max(total, 1.0)
    for _ in range(iterations):
        x, y, th, k = evaluate(pieces, s)
        cos, sin = np.cos(th), np.sin(th)
        f = (x - px) * cos + (y - py) * sin
        d = (py - y) * cos - (px - x) * sin
        fp = 1.0 - k * d
        lo = np.where(f < 0.0, s, lo)
        hi = np.where(f > 0.0, s, hi)
        safe_fp = np.where(fp > 0.0, fp, 1.0)
        step = np.where(fp > 0.0, -f / safe_fp, -f)
        new = s + step
        outside = ~((new >= lo) & (new <= hi))
        bracketed = np.isfinite(lo) & np.isfinite(hi)
        new = np.where(outside & bracketed, 0.5 * (lo + hi), new)
        done = np.all(np.abs(new - s) <= tol)
        s = new
        if done:
            break
    x, y, th, _ = evaluate(pieces, s)
    d = (py - y) * np.cos(th) - (px - x) * np.sin(th)
    return s, d, th


def project(pieces: Pieces, px, py, s_lo=None, s_hi=None, n_samples=65, ds=1.0):
    """Arc length, signed lateral offset and road heading of the nearest road point.

    Parameters
    ----------
    pieces : Pieces
    px, py : array_like
        Points [m].
    s_lo, s_hi : array_like, optional
        Per-point search window [m]; sampled with ``n_samples`` points, then
        refined. Without a window the whole chain is searched (k-d tree over
        samples ``ds`` apart [m]).
    n_samples : int
        Samples per window.
    ds : float
        Sample spacing of the global search [m].

    Returns
    -------
    s, d, theta : ndarray
        Arc length [m] of the foot point, offset [m] along the left normal
        (left positive) and road heading there [rad].
    """
    # Imported here: road checks and evaluation need no KD-tree (a fast CLI start).
    from scipy.spatial import cKDTree

    px, py = np.broadcast_arrays(np.asarray(px, dtype=float), np.asarray(py, dtype=float))
    shape = px.shape
    px, py = px.ravel(), py.ravel()
    if s_lo is None:
        total = float(pieces.s0[-1] + pieces.length[-1])
        grid = np.linspace(0.0, total, max(3, int(np.ceil(total / ds)) + 1))
        gx, gy, _, _ = evaluate(pieces, grid)
        _, i = cKDTree(np.column_stack((gx, gy))).query(np.column_stack((px, py)))
        s = grid[i]
        lo = np.where(i > 0, grid[np.maximum(i - 1, 0)], -np.inf)
        hi = np.where(i < grid.size - 1, grid[np.minimum(i + 1, grid.size - 1)], np.inf)
    else:
        s_lo = np.broadcast_to(np.asarray(s_lo, dtype=float), shape).ravel()
        s_hi = np.broadcast_to(np.asarray(s_hi, dtype=float), shape).ravel()
        frac = np.linspace(0.0, 1.0, n_samples)
        grid = s_lo[:, None] + (s_hi - s_lo)[:, None] * frac[None, :]
        gx, gy, _, _ = evaluate(pieces, grid)
        i = np.argmin((gx - px[:, None]) ** 2 + (gy - py[:, None]) ** 2, axis=1)
        rows = np.arange(px.size)
        s = grid[rows, i]
        lo = np.where(i > 0, grid[rows, np.maximum(i - 1, 0)], -np.inf)
        hi = np.where(i < n_samples - 1, grid[rows, np.minimum(i + 1, n_samples - 1)], np.inf)
    s, d, th = _refine(pieces, px, py, s, lo, hi)
    return s.reshape(shape), d.reshape(shape), th.reshape(shape)


#: Points per block of :func:`project_near` (bounds its temporaries).
_NEAR_BLOCK = 1 << 17


def _near_block(pieces, px, py, s_guess, window, kappa_max, iterations):
    total = float(pieces.s0[-1] + pieces.length[-1])
    tol = 1e-12 * max(total, 1.0)
    s = s_guess.copy()
    lo, hi = s_guess - window, s_guess + window
    active = np.arange(px.size)
    converged = np.zeros(px.size, dtype=bool)
    for _ in range(iterations):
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
        if active.size == 0:
            break
    x, y, th, _ = evaluate(pieces, s)
    d = (py - y) * np.cos(th) - (px - x) * np.sin(th)
    # The squared distance g(s) = |P(s) - p|^2 / 2 has g'' = 1 - kappa (p - P).N >=
    # 1 - kappa_max |p - P(s)|, and |p - P(s)| <= |d| + 2 window over the window: below
    # that bound g is strictly convex there and the Newton root is the window's minimum.
    ok = converged & (np.abs(s - s_guess) < window - 1e-6) \
        & ((np.abs(d) + 2.0 * window) * kappa_max < 1.0)
    bad = np.nonzero(~ok)[0]
    n_samples = max(65, int(np.ceil(2.0 * window)) + 1)
    for i in range(0, bad.size, _NEAR_BLOCK // n_samples):
        b = bad[i:i + _NEAR_BLOCK // n_samples]
        s[b], d[b], th[b] = project(pieces, px[b], py[b], s_guess[b] - window,
                                    s_guess[b] + window, n_samples=n_samples)
    return s, d, th


def project_near(pieces: Pieces, px, py, s_guess, window=30.0, iterations=50):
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
    this, does not converge or leaves the window is projected by the sampled
    search of :func:`project` instead.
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
