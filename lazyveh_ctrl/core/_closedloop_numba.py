r"""The compiled twin of :func:`lazyveh_ctrl.core.closedloop.closed_loop_metrics` (numba).

Imported only by ``closed_loop_metrics(..., kernel="numba")``: importing it
imports numba (:func:`lazyveh_ctrl.core.accel.numba_module`) and compiles
nothing; each kernel is compiled on its first call, or loaded from numba's
cache (:func:`lazyveh_ctrl.core.accel.cache_dir`).

The kernel is the numpy one's (:mod:`lazyveh_ctrl.core.closedloop`, the
reference): the same law, path model (1.55), RK4 (:func:`lazyveh_ctrl.core.
integrate.rk4`: the first stage of a step is the last derivative of the one
before) and metrics, each operation in the numpy kernel's order, one car at
a time inside a loop over the cars of a batch, so a car's metrics do not
depend on its batch. What differs is where the cross-track error of a sample
is measured: in the compiled loop wherever the numpy kernel uses a closed
form (the arc offset, the local clothoid expansion, the closed-form projection
of a car off the road onto a window that is one line or arc), and otherwise
(near a join, at the last sample, a far car whose window holds a clothoid or
a join) by the numpy kernel's own functions
(:func:`~lazyveh_ctrl.core.closedloop.near_errors`,
:func:`~lazyveh_ctrl.core.closedloop.far_errors`) on the points the compiled
loop hands back, a block of samples at a time. The choice is made per car
(the numpy kernel makes it per batch near joins), and the trapezoidal sum of
:math:`e^2` is summed per sample with the weights of the trapezoidal rule:
the metrics agree with the numpy kernel's to round-off
(``tests/test_accel.py`` checks 1e-12).

It runs the linear plant (1.14) at a constant speed with the ideal
actuator and a time-based feed-forward (the sweeps' and the Monte Carlo's
runs); :func:`~lazyveh_ctrl.core.closedloop.check_compiled` refuses another.
"""

from __future__ import annotations

import math

import numpy as np

from lazyveh_ctrl.core import closedloop, geometry
from lazyveh_ctrl.core.accel import numba_module
from lazyveh_ctrl.core.model import lateral_acceleration, state_matrices

numba = numba_module()

#: Entries of the buffer of points handed back per block of samples (bounds its memory:
#: 5 arrays of 8 bytes each, about 10 MB).
_DEFER_POINTS = 1 << 18
#: Most output samples per call of the compiled loop.
_BLOCK_SAMPLES = 256

_LINE_KAPPA = 1e-100  # as core.geometry's: below it an arc is a line


@numba.njit(cache=True, error_model="numpy")
def _rhs(vy, r, ey, ep, ex, ce, se, vk, c, v, pa, g):
    # closedloop._rk4's rhs, constant speed, no actuator: its operations in its order;
    # pa = (a00, a01, a10, a11, b0, b1), g the gain
    a00, a01, a10, a11, b0, b1 = pa
    g0, g1, g2, g3 = g
    w = r - vk
    eyd = se * v
    exd = ce - 1.0
    vyd = a00 * vy
    rd = a10 * vy
    dce = se * w
    dse = ce * w
    dce *= -1.0
    eyd += vy * ce
    eyd -= ex * vk
    exd *= v
    exd -= vy * se
    exd += ey * vk
    d = ey * -g0
    d -= eyd * g1
    d -= ep * g2
    d -= r * g3
    d += c
    vyd += a01 * r
    vyd += b0 * d
    rd += a11 * r
    rd += b1 * d
    return vyd, rd, eyd, w, exd, dce, dse, d


@numba.njit(cache=True, error_model="numpy")
def _local_offset(e_x, e_y, kappa, rate):
    # closedloop._local_offset on floats
    s = e_x
    d = 0.0
    for newton in range(2):
        th = s * (kappa + 0.5 * rate * s)
        s2 = s * s
        k2 = kappa * kappa
        x = s - s2 * s * (k2 / 6.0 + kappa * rate * s / 8.0 + rate * rate * s2 / 40.0
                          - k2 * k2 * s2 / 120.0)
        y = s2 * (kappa / 2.0 + rate * s / 6.0 - k2 * kappa * s2 / 24.0
                  - k2 * rate * s2 * s / 20.0)
        ct, st = math.cos(th), math.sin(th)
        dx, dy = e_x - x, e_y - y
        d = dy * ct - dx * st
        if newton == 0:
            f = dx * ct + dy * st
            s = s + f / (1.0 - (kappa + rate * s) * d)
    return d


@numba.njit(cache=True, error_model="numpy")
def _arc_offset(e_x, e_y, kappa):
    # closedloop._arc_offset on floats
    ke = kappa * e_x
    q = 1.0 - kappa * e_y
    return (2.0 * e_y - kappa * (e_x * e_x + e_y * e_y)) / (1.0 + math.sqrt(ke * ke + q * q))


@numba.njit(cache=True, error_model="numpy")
def _window_offset(ex, ey, k, window):
    # geometry.project_frame's closed form on a window that is one line or arc of
    # curvature k: the circle's nearest point if the window holds it, else its end on the
    # side of e_x; the signed distance
    if abs(k) > _LINE_KAPPA:
        u = math.atan2(k * ex, 1.0 - k * ey) / k
    else:
        u = ex
    if not abs(u) <= window:
        u = window if ex > 0.0 else -window
    half = 0.5 * k * u
    sh, ch = math.sin(half), math.cos(half)
    ratio = 1.0 if half == 0.0 else sh / half
    cx, cy = u * ratio * ch, u * ratio * sh
    sin, cos = 2.0 * sh * ch, 1.0 - 2.0 * sh * sh
    dx, dy = ex - cx, ey - cy
    dd = dy * cos - dx * sin
    if abs(u) == window:
        dd = (-1.0 if dd < 0.0 else 1.0) * math.hypot(dx, dy)
    return dd


# The batch in tiles of _W cars, each tile _R rows of _W values in one flat array: the
# loops over a tile's lanes have a fixed length and fixed offsets, which the compiler
# turns into vector instructions (no aliasing to rule out at run time).
_W = 8
_X = 0  # the seven states (v_y, r, e_y, e_psi, e_x, cos e_psi, sin e_psi)
_K = 7  # the first stage of the next step (rk4's k1)
_D = 14  # the steer at the last stage
_DP = 15  # the steer at the previous output sample
_C = 16  # the plant: a00, a01, a10, a11, b0, b1
_AY = 22  # a_y = ay0 v_y + ay1 r + ay2 delta, eq. (1.69)
_MAX_E, _SQ, _MAX_D, _MAX_RATE, _MAX_AY = 25, 26, 27, 28, 29
_FLAG = 30  # 1.0: the sample's cross-track error is measured outside the lane loop
_R = 31


@numba.njit(cache=True, error_model="numpy")
def _steps(S, tiles, i0, i1, steps, v, vks, cs, g):
    # RK4 steps i0 .. i1 - 1 of every car (rk4's scheme and closedloop._rk4's law)
    for i in range(i0, i1):
        j = 2 * i
        h = steps[i]
        hh = 0.5 * h
        h6 = h / 6.0
        vk1, c1, vk2, c2 = vks[j + 1], cs[j + 1], vks[j + 2], cs[j + 2]
        for t in range(tiles):
            b = t * (_R * _W)
            for lane in range(_W):
                o = b + lane
                x0, x1, x2, x3 = S[o], S[o + _W], S[o + 2 * _W], S[o + 3 * _W]
                x4, x5, x6 = S[o + 4 * _W], S[o + 5 * _W], S[o + 6 * _W]
                k = o + _K * _W
                p0, p1, p2, p3 = S[k], S[k + _W], S[k + 2 * _W], S[k + 3 * _W]
                p4, p5, p6 = S[k + 4 * _W], S[k + 5 * _W], S[k + 6 * _W]
                c = o + _C * _W
                pa = (S[c], S[c + _W], S[c + 2 * _W], S[c + 3 * _W], S[c + 4 * _W],
                      S[c + 5 * _W])
                r0, r1, r2, r3, r4, r5, r6, _ = _rhs(
                    p0 * hh + x0, p1 * hh + x1, p2 * hh + x2, p3 * hh + x3, p4 * hh + x4,
                    p5 * hh + x5, p6 * hh + x6, vk1, c1, v, pa, g)
                s0, s1, s2, s3, s4, s5, s6, _ = _rhs(
                    r0 * hh + x0, r1 * hh + x1, r2 * hh + x2, r3 * hh + x3, r4 * hh + x4,
                    r5 * hh + x5, r6 * hh + x6, vk1, c1, v, pa, g)
                u0, u1, u2, u3, u4, u5, u6, _ = _rhs(
                    s0 * h + x0, s1 * h + x1, s2 * h + x2, s3 * h + x3, s4 * h + x4,
                    s5 * h + x5, s6 * h + x6, vk2, c2, v, pa, g)
                x0 = ((r0 + s0) * 2.0 + p0 + u0) * h6 + x0
                x1 = ((r1 + s1) * 2.0 + p1 + u1) * h6 + x1
                x2 = ((r2 + s2) * 2.0 + p2 + u2) * h6 + x2
                x3 = ((r3 + s3) * 2.0 + p3 + u3) * h6 + x3
                x4 = ((r4 + s4) * 2.0 + p4 + u4) * h6 + x4
                x5 = ((r5 + s5) * 2.0 + p5 + u5) * h6 + x5
                x6 = ((r6 + s6) * 2.0 + p6 + u6) * h6 + x6
                q0, q1, q2, q3, q4, q5, q6, d = _rhs(x0, x1, x2, x3, x4, x5, x6, vk2, c2, v,
                                                     pa, g)
                S[o], S[o + _W], S[o + 2 * _W], S[o + 3 * _W] = x0, x1, x2, x3
                S[o + 4 * _W], S[o + 5 * _W], S[o + 6 * _W] = x4, x5, x6
                S[k], S[k + _W], S[k + 2 * _W], S[k + 3 * _W] = q0, q1, q2, q3
                S[k + 4 * _W], S[k + 5 * _W], S[k + 6 * _W] = q4, q5, q6
                S[o + _D * _W] = d


@numba.njit(cache=True, error_model="numpy", inline="always")
def _max(acc, value):
    # np.maximum's: nan propagates (a select, which the lanes vectorise)
    return acc if (acc >= value) | (acc != acc) else value


@numba.njit(cache=True, error_model="numpy", inline="always")
def _lane(S, o, dt, weight, kappa, rate, join_gap, local_range, join_margin, every, clothoid):
    # one car's metrics at an output sample; whether it is flagged
    vy, r, ey, ex = S[o], S[o + _W], S[o + 2 * _W], S[o + 4 * _W]
    d = S[o + _D * _W]
    a_y = abs(S[o + _AY * _W] * vy + S[o + (_AY + 1) * _W] * r + S[o + (_AY + 2) * _W] * d)
    S[o + _MAX_D * _W] = _max(S[o + _MAX_D * _W], abs(d))
    S[o + _MAX_RATE * _W] = _max(S[o + _MAX_RATE * _W], abs(d - S[o + _DP * _W]) / dt)
    S[o + _MAX_AY * _W] = _max(S[o + _MAX_AY * _W], a_y)
    S[o + _DP * _W] = d
    flag = (every | (abs(ex) > local_range) | (abs(ey) > local_range)
            | (abs(join_gap) <= abs(ex) + join_margin))
    if clothoid:
        e = _local_offset(ex, ey, kappa, rate)
    else:
        e = _arc_offset(ex, ey, kappa)
    e = 0.0 if flag else e
    S[o + _MAX_E * _W] = _max(S[o + _MAX_E * _W], abs(e))
    S[o + _SQ * _W] += weight * (e * e)
    S[o + _FLAG * _W] = 1.0 if flag else 0.0
    return flag


@numba.njit(cache=True, error_model="numpy")
def _sample(S, tiles, dt, weight, kappa, rate, join_gap, local_range, join_margin, every):
    # The metrics at an output sample, in the lanes (the accumulators start at 0, the
    # previous steer at the first's, dt = inf at the first sample); returns how many cars
    # are flagged: every car when `every` (the last sample), else those off the road or
    # near a join, whose cross-track error _handed measures. On an arc or line the
    # lanes vectorise; on a clothoid the local expansion's cos and sin are calls.
    flagged = 0
    if rate == 0.0:
        for t in range(tiles):
            for lane in range(_W):
                flagged += _lane(S, t * (_R * _W) + lane, dt, weight, kappa, rate, join_gap,
                                 local_range, join_margin, every, False)
    else:
        for t in range(tiles):
            for lane in range(_W):
                flagged += _lane(S, t * (_R * _W) + lane, dt, weight, kappa, rate, join_gap,
                                 local_range, join_margin, every, True)
    return flagged


@numba.njit(cache=True, error_model="numpy")
def _handed(S, nb, m, weight, arc, local_range, window, every, defer, nd):
    # The flagged cars of sample m: a far car on a window that is one line or arc in closed
    # form, here (not at the last sample, `every`: its heading errors come from numpy); the
    # others into defer (sample, car, e_x, e_y, e_psi) after entry nd. Returns the count.
    for q in range(nb):
        o = (q // _W) * (_R * _W) + q % _W
        if S[o + _FLAG * _W] == 0.0:
            continue
        ey, ep, ex = S[o + 2 * _W], S[o + 3 * _W], S[o + 4 * _W]
        far = abs(ex) > local_range or abs(ey) > local_range
        if far and not every and not math.isnan(arc):
            e = _window_offset(ex, ey, arc, window)
            S[o + _MAX_E * _W] = _max(S[o + _MAX_E * _W], abs(e))
            S[o + _SQ * _W] += weight * (e * e)
            continue
        defer[0, nd] = m
        defer[1, nd] = q
        defer[2, nd] = ex
        defer[3, nd] = ey
        defer[4, nd] = ep
        nd += 1
    return nd


def _run_block(S, tiles, nb, n0, n1, substeps, steps, v, vks, cs, g, t, weight, kappa, rate,
               join_gap, arc, defer):
    """Output samples n0 + 1 .. n1 (and n0 when it is 0): the steps and the metrics.

    The points handed to numpy go to ``defer``; their count is returned. The loop over
    the samples is Python's (a call per sample costs microseconds; compiling it with the
    kernels it calls would double their compile time).
    """
    last = t.size - 1
    nd = 0
    reach, margin, window = closedloop.LOCAL_OFFSET_RANGE, closedloop._JOIN_MARGIN, geometry.WINDOW
    for n in range(n0 - 1 if n0 == 0 else n0, n1):
        if n >= n0:
            _steps(S, tiles, n * substeps, (n + 1) * substeps, steps, v, vks, cs, g)
        m = n + 1
        dt = t[m] - t[m - 1] if m > 0 else np.inf
        every = m == last
        if _sample(S, tiles, dt, weight[m], kappa[m], rate[m], join_gap[m], reach, margin,
                   every):
            nd = _handed(S, nb, m, weight[m], arc[m], reach, window, every, defer, nd)
    return nd


@numba.njit(cache=True, error_model="numpy")
def _first_stage(S, tiles, v, vk, c, g):
    # rk4's first k1 and the steer at stage 0
    for t in range(tiles):
        b = t * (_R * _W)
        for lane in range(_W):
            o = b + lane
            pa = (S[o + _C * _W], S[o + (_C + 1) * _W], S[o + (_C + 2) * _W],
                  S[o + (_C + 3) * _W], S[o + (_C + 4) * _W], S[o + (_C + 5) * _W])
            k = _rhs(S[o], S[o + _W], S[o + 2 * _W], S[o + 3 * _W], S[o + 4 * _W],
                     S[o + 5 * _W], S[o + 6 * _W], vk, c, v, pa, g)
            for i in range(7):
                S[o + (_K + i) * _W] = k[i]
            S[o + _D * _W] = k[7]
            S[o + _DP * _W] = k[7]


def closed_loop_metrics(setup, params, x0) -> closedloop.FollowMetrics:
    """:func:`lazyveh_ctrl.core.closedloop.closed_loop_metrics` on the compiled kernel."""
    p = closedloop._plant_rows(params)
    nb = p.shape[0]
    closedloop.check_stable_step(setup, p)  # never a blown-up run
    rows = np.array(closedloop._initial_rows(x0, nb, setup))
    v = float(setup.v_x)
    a, b = state_matrices(p, v)
    one, zero = np.ones(nb), np.zeros(nb)
    tiles = -(-nb // _W)
    pad = tiles * _W - nb  # the last car again, dropped at the end
    table = np.zeros((_R, tiles * _W))
    table[_X:_X + 7] = np.pad(rows, ((0, 0), (0, pad)), mode="edge")
    plant = np.array([a[:, 0, 0], a[:, 0, 1], a[:, 1, 0], a[:, 1, 1], b[:, 0], b[:, 1],
                      lateral_acceleration(p, v, one, zero, zero),
                      lateral_acceleration(p, v, zero, one, zero),
                      lateral_acceleration(p, 1.0, zero, zero, one)])
    table[_C:_AY + 3] = np.pad(plant, ((0, 0), (0, pad)), mode="edge")
    S = np.ascontiguousarray(table.reshape(_R, tiles, _W).transpose(1, 0, 2)).ravel()
    g = tuple(float(q) for q in setup.gain)
    t = setup.timepts
    dts = np.diff(t)
    weight = 0.5 * (np.append(dts, 0.0) + np.append(0.0, dts))  # the trapezoidal rule's
    arc = geometry.window_arc(setup.pieces, setup.s_ref)
    vks, cs, steps = setup.yaw_rate_ref, setup.delta_ref, setup.steps
    block = max(1, min(_BLOCK_SAMPLES, _DEFER_POINTS // nb))
    defer = np.empty((5, nb * (block + 1)))
    _first_stage(S, tiles, v, float(vks[0]), float(cs[0]), g)
    last = t.size - 1
    final = None
    for n0 in range(0, last, block):
        n1 = min(n0 + block, last)
        nd = _run_block(S, tiles, nb, n0, n1, setup.substeps, steps, v, vks, cs, g, t, weight,
                        setup.road_kappa, setup.road_rate, setup.join_gap, arc, defer)
        if nd:
            got = _measure(setup, defer[:, :nd], weight, S, nb, last)
            final = final if got is None else got
    acc = S.reshape(tiles, _R, _W).transpose(1, 0, 2).reshape(_R, -1)[:, :nb]
    return closedloop.FollowMetrics(
        max_cross_track_error=acc[_MAX_E].copy(),
        rms_cross_track_error=np.sqrt(acc[_SQ] / (t[-1] - t[0])),
        final_heading_error=final, max_delta=acc[_MAX_D].copy(),
        max_delta_rate=acc[_MAX_RATE].copy(), max_a_y=acc[_MAX_AY].copy())


def _measure(setup, pts, weight, S, nb, last):
    """The handed-back points' errors into the metrics; the heading errors at the end."""
    n, q = pts[0].astype(np.intp), pts[1].astype(np.intp)
    ex, ey, ep = pts[2], pts[3], pts[4]
    reach = closedloop.LOCAL_OFFSET_RANGE
    far = (np.abs(ex) > reach) | (np.abs(ey) > reach)
    e, he = np.empty(n.size), np.empty(n.size)
    for sel, fn in ((far, closedloop.far_errors), (~far, closedloop.near_errors)):
        i = np.flatnonzero(sel)
        if i.size:
            e[i], he[i] = fn(setup, n[i], ex[i], ey[i], ep[i])
    at = (q // _W) * (_R * _W) + q % _W
    np.maximum.at(S, at + _MAX_E * _W, np.abs(e))
    np.add.at(S, at + _SQ * _W, weight[n] * (e * e))
    end = np.flatnonzero(n == last)
    if end.size == 0:
        return None
    final = np.empty(nb)
    final[q[end]] = he[end]
    return final
