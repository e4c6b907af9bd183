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
is measured: in the compiled loop wherever it is a closed form or the exact
projection of :func:`lazyveh_ctrl.core.geometry.project_frame` on two pieces
(the arc offset, the local clothoid expansion, a car off the road on a window
of one line or arc, or of two pieces: their ends, the convexity bound and the
bracketed Newton on scipy's Fresnel integrals, and where that bound does not
decide the cuts of :func:`~lazyveh_ctrl.core.geometry.project`, from the
windows' :func:`~lazyveh_ctrl.core.geometry.frame_windows`), and otherwise
(near a join, at the last sample, a window of three pieces) by the numpy
kernel's own functions
(:func:`~lazyveh_ctrl.core.closedloop.near_errors`,
:func:`~lazyveh_ctrl.core.closedloop.far_errors`) on the points the compiled
loop hands back, a block of samples at a time. The choice is made per car
(the numpy kernel makes it per batch near joins), and the trapezoidal sum of
:math:`e^2` is summed per sample with the weights of the trapezoidal rule:
the metrics agree with the numpy kernel's to round-off
(``tests/test_accel.py`` checks 1e-12).

It runs the linear plant (1.14) at a constant speed with the ideal
actuator and a time-based feed-forward (the sweeps' and the Monte Carlo's
runs), on flat and banked roads (the road roll's :math:`-g\sin\phi` on
:math:`\dot v_y` as the numpy kernel takes it);
:func:`~lazyveh_ctrl.core.closedloop.check_compiled` refuses another.
"""

from __future__ import annotations

import math

import numpy as np

from lazyveh_ctrl.core import closedloop, geometry
from lazyveh_ctrl.core.accel import numba_module
from lazyveh_ctrl.core.model import lateral_acceleration, state_matrices

numba = numba_module()

from llvmlite import binding as _llvm  # noqa: E402
from numba.core import cgutils as _cgutils  # noqa: E402
from numba.extending import get_cython_function_address as _cython_address  # noqa: E402

# scipy's Fresnel integrals (the function scipy.special.fresnel runs, so the same numbers),
# called by symbol name: the compiled code refers to it by name and stays cacheable
_llvm.add_symbol("lazyveh_ctrl_fresnel",
                 _cython_address("scipy.special.cython_special", "__pyx_fuse_1fresnel"))
_ptr = numba.types.CPointer(numba.types.float64)
_fresnel_c = numba.types.ExternalFunction(
    "lazyveh_ctrl_fresnel", numba.types.void(numba.types.float64, _ptr, _ptr))


@numba.extending.intrinsic
def _item_ptr(typingctx, arr, idx):
    # the address of arr[idx]
    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        return _cgutils.get_item_pointer(context, builder, signature.args[0], ary, [args[1]])

    return _ptr(arr, idx), codegen

# The compiled functions: those only other compiled functions call have no wrapper for
# Python's calls (no_cpython_wrapper), and none a C callback's: less to compile.
_outer = numba.njit(cache=True, error_model="numpy", no_cfunc_wrapper=True)
_inner = numba.njit(cache=True, error_model="numpy", no_cfunc_wrapper=True,
                    no_cpython_wrapper=True)

# The compiled functions read geometry.frame_windows' rows by position: these.
if [geometry.FRAME_WINDOW_ROWS.index(k) for k in (
        "kind", "lo", "ua1", "kappa1", "ax1", "bx1", "xj", "ua2", "kappa2", "ax2", "bx2",
        "pa_c", "root1", "root2", "tol")] != [0, 1, 6, 8, 10, 14, 18, 23, 25, 27, 31, 35, 39,
                                              46, 53]:
    raise ImportError("core.geometry.FRAME_WINDOW_ROWS changed: update _closedloop_numba")

#: Entries of the buffer of points handed back per block of samples (bounds its memory:
#: 5 arrays of 8 bytes each, about 10 MB).
_DEFER_POINTS = 1 << 18
#: Most output samples per call of the compiled loop.
_BLOCK_SAMPLES = 256

_LINE_KAPPA = 1e-100  # as core.geometry's: below it an arc is a line
_NEWTON_STEPS = 60  # as core.geometry's: most Newton steps on a clothoid interval
_SPLIT, _DEPTH = 4, 24  # as core.geometry's: pieces an undecided interval is cut into, cuts
_STACK = 64  # most intervals open at once in _split


@_inner
def _rhs(vy, r, ey, ep, ex, ce, se, vk, c, gr, v, pa, g):
    # closedloop._rk4's rhs, constant speed, no actuator: its operations in its order;
    # pa = (a00, a01, a10, a11, b0, b1), g the gain, gr = g sin(phi) of the road roll (0.0
    # on a flat road: subtracting it changes no bit)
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
    vyd = vyd - gr
    return vyd, rd, eyd, w, exd, dce, dse, d


@_inner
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


@_inner
def _arc_offset(e_x, e_y, kappa):
    # closedloop._arc_offset on floats
    ke = kappa * e_x
    q = 1.0 - kappa * e_y
    return (2.0 * e_y - kappa * (e_x * e_x + e_y * e_y)) / (1.0 + math.sqrt(ke * ke + q * q))


@_outer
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


@_inner
def _ends(px, py, x, y, c, s):
    # geometry._ends: squared distance, slope g'/2 and normal offset from a road point
    dx, dy = x - px, y - py
    return dx * dx + dy * dy, dx * c + dy * s, dx * s - dy * c


@_inner
def _point(u, kappa, rate, cc, scratch):
    # geometry._Curve.point at u: x, y, theta; cc = (root, w0, s0, c0, rc, rs, sg) of a
    # clothoid (the Fresnel integrals), a line or arc by its chord
    th = u * (kappa + 0.5 * rate * u)
    if rate == 0.0:
        half = 0.5 * kappa * u
        sh = math.sin(half)
        chord = u * (1.0 if half == 0.0 else sh / half)
        return chord * math.cos(half), chord * sh, th
    root, w0, s0, c0, rc, rs, sg = cc
    _fresnel_c((u + w0) * root, _item_ptr(scratch, 0), _item_ptr(scratch, 1))
    dc, ds = scratch[1] - c0, sg * (scratch[0] - s0)
    return rc * dc - rs * ds, rs * dc + rc * ds, th


@_inner
def _shape(ka, kb, ln, ga, gb, da, db):
    # geometry._curve_convexity: 1 convex, -1 concave, 0 undecided
    spread = 0.25 * max(abs(ka), abs(kb)) * (math.sqrt(ga) + math.sqrt(gb) + ln) * ln
    dm = 0.5 * (da + db)
    c1, c2, c3, c4 = ka * (dm - spread), ka * (dm + spread), kb * (dm - spread), kb * (
        dm + spread)
    hi = max(max(c1, c2), max(c3, c4))
    lo = min(min(c1, c2), min(c3, c4))
    return 1 if hi < 1.0 else (-1 if lo > 1.0 else 0)


@_inner
def _newton(ex, ey, lo_, hi_, fa, fb, kappa, rate, cc, tol, scratch):
    # geometry._nearest_on_curve's bracketed Newton on a convex clothoid interval whose
    # slope goes from fa < 0 to fb > 0, from the secant's root
    ur = lo_ + (hi_ - lo_) * (fa / (fa - fb))
    for _ in range(_NEWTON_STEPS):
        uu = ur
        x, y, th = _point(uu, kappa, rate, cc, scratch)
        _, f, d = _ends(ex, ey, x, y, math.cos(th), math.sin(th))
        la = uu if f < 0.0 else lo_
        ha = uu if f > 0.0 else hi_
        lo_, hi_ = la, ha
        fp = 1.0 - (kappa + rate * uu) * d
        new = uu - f / (fp if fp > 0.0 else 1.0)
        if not (fp > 0.0 and new >= la and new <= ha):
            new = 0.5 * (la + ha)
        done = abs(new - uu) <= tol or f == 0.0
        ur = uu if f == 0.0 else new
        if done:
            break
    return ur


@_inner
def _split(ex, ey, ua, ub, kappa, rate, a, b, cc, tol, scratch, stack):
    # The nearest point of a clothoid part whose convexity bound does not decide: the part
    # cut in _SPLIT pieces (up to _DEPTH times, at most stack's columns open), each decided
    # one concave (its ends) or convex (its ends, or the bracketed Newton where its slope
    # changes sign), a piece that cannot hold a nearer point dropped, as geometry.project
    # cuts its sub-pieces: the least squared distance of all; nan if the stack fills
    best_g, best_u = (b[0], ub) if b[0] < a[0] else (a[0], ua)
    cap = stack.shape[1]
    stack[0, 0], stack[1, 0], stack[8, 0] = ua, ub, 0.0
    stack[2, 0], stack[3, 0], stack[4, 0] = a[0], a[1], a[2]
    stack[5, 0], stack[6, 0], stack[7, 0] = b[0], b[1], b[2]
    top = 1
    while top > 0:
        top -= 1
        u0, u1, depth = stack[0, top], stack[1, top], stack[8, top]
        g0, f0, d0 = stack[2, top], stack[3, top], stack[4, top]
        g1, f1, d1 = stack[5, top], stack[6, top], stack[7, top]
        if not 0.5 * (math.sqrt(g0) + math.sqrt(g1) - (u1 - u0)) <= math.sqrt(best_g):
            continue  # no point of it is nearer (geometry._nearest_block drops it too)
        shape = _shape(kappa + rate * u0, kappa + rate * u1, u1 - u0, g0, g1, d0, d1)
        if shape == 1 and f0 < 0.0 and f1 > 0.0:
            u = _newton(ex, ey, u0, u1, f0, f1, kappa, rate, cc, tol, scratch)
            x, y, _ = _point(u, kappa, rate, cc, scratch)
            g = (x - ex) * (x - ex) + (y - ey) * (y - ey)
            if g < best_g:
                best_g, best_u = g, u
        elif shape == 0 and depth < _DEPTH:  # at the last cut its ends stand for it
            if top + _SPLIT > cap:
                return np.nan
            gp, fp, dp, up = g0, f0, d0, u0
            for k in range(1, _SPLIT + 1):
                uk = u1 if k == _SPLIT else u0 + (u1 - u0) * (k / _SPLIT)
                if k == _SPLIT:
                    gk, fk, dk = g1, f1, d1
                else:
                    x, y, th = _point(uk, kappa, rate, cc, scratch)
                    gk, fk, dk = _ends(ex, ey, x, y, math.cos(th), math.sin(th))
                    if gk < best_g:
                        best_g, best_u = gk, uk
                stack[0, top], stack[1, top], stack[8, top] = up, uk, depth + 1.0
                stack[2, top], stack[3, top], stack[4, top] = gp, fp, dp
                stack[5, top], stack[6, top], stack[7, top] = gk, fk, dk
                top += 1
                gp, fp, dp, up = gk, fk, dk, uk
    return best_u


@_inner
def _part(ex, ey, ua, ub, kappa, rate, ax, ay, ac, as_, bx, by, bc, bs, cc, tol, scratch,
          stack):
    # geometry._nearest_on_curve for one point off the road: u, its point (x, y, theta),
    # and which end it is (0: ua, 1: ub, 2: inside); where the convexity bound does not
    # decide, the part cut in pieces (_split); u nan where even they do not
    ga, fa, da = _ends(ex, ey, ax, ay, ac, as_)
    gb, fb, db = _ends(ex, ey, bx, by, bc, bs)
    at = 1 if gb < ga else 0
    u = ub if at == 1 else ua
    if rate == 0.0:
        if abs(kappa) > _LINE_KAPPA:
            uc = math.atan2(kappa * ex, 1.0 - kappa * ey) / kappa
            if uc >= ua and uc <= ub:
                u, at = uc, 2
        else:
            uc = min(max(ex, ua), ub)
            if uc != u:
                u, at = uc, 2
    else:
        shape = _shape(kappa + rate * ua, kappa + rate * ub, ub - ua, ga, gb, da, db)
        if shape == 0:
            u = _split(ex, ey, ua, ub, kappa, rate, (ga, fa, da), (gb, fb, db), cc, tol,
                       scratch, stack)
            if math.isnan(u):
                return np.nan, 0.0, 0.0, 0.0, 2
            at = 0 if u == ua else (1 if u == ub else 2)
        elif shape == 1 and fa < 0.0 and fb > 0.0:
            u, at = _newton(ex, ey, ua, ub, fa, fb, kappa, rate, cc, tol, scratch), 2
    if at == 0:
        return u, ax, ay, u * (kappa + 0.5 * rate * u), 0
    if at == 1:
        return u, bx, by, u * (kappa + 0.5 * rate * u), 1
    x, y, th = _point(u, kappa, rate, cc, scratch)
    return u, x, y, th, 2


@_outer
def _two_offset(ex, ey, w, window, scratch, stack):
    # geometry.project_frame's two-piece path for one point, on frame_windows' column w:
    # the signed distance, nan where numpy must decide
    lo, hi, sr, s_j, a_side = w[1], w[2], w[3], w[4], w[5] != 0.0
    tol = w[53]
    u1, x1, y1, t1, at1 = _part(ex, ey, w[6], w[7], w[8], w[9], w[10], w[11], w[12], w[13],
                                w[14], w[15], w[16], w[17],
                                (w[39], w[40], w[41], w[42], w[43], w[44], w[45]), tol, scratch,
                                stack)
    if math.isnan(u1):
        return np.nan
    g1 = (x1 - ex) * (x1 - ex) + (y1 - ey) * (y1 - ey)
    s_f = lo if u1 == -window else (hi if u1 == window else sr + u1)
    x_f, y_f = x1, y1
    if at1 == 0:
        cp, sp = w[12], w[13]
    elif at1 == 1:
        cp, sp = w[16], w[17]
    else:
        cp, sp = math.cos(t1), math.sin(t1)
    if math.isfinite(s_j):
        xj, yj, cj, sj, tj = w[18], w[19], w[20], w[21], w[22]
        qx = (ex - xj) * cj + (ey - yj) * sj
        qy = (ey - yj) * cj - (ex - xj) * sj
        ua2, ub2 = w[23], w[24]
        u2, x2, y2, t2, at2 = _part(qx, qy, ua2, ub2, w[25], w[26], w[27], w[28], w[29],
                                    w[30], w[31], w[32], w[33], w[34],
                                    (w[46], w[47], w[48], w[49], w[50], w[51], w[52]), tol,
                                    scratch, stack)
        if math.isnan(u2):
            return np.nan
        g2 = (x2 - qx) * (x2 - qx) + (y2 - qy) * (y2 - qy)
        if g2 < g1 or (g2 == g1 and not a_side):
            if u2 == ua2:
                s_f = s_j if a_side else lo
            elif u2 == ub2:
                s_f = hi if a_side else s_j
            else:
                s_f = s_j + u2
            if at2 == 0:
                cp, sp = w[35], w[36]
            elif at2 == 1:
                cp, sp = w[37], w[38]
            else:
                cp, sp = math.cos(tj + t2), math.sin(tj + t2)
            x_f = xj + x2 * cj - y2 * sj
            y_f = yj + x2 * sj + y2 * cj
    g_f, _, d_f = _ends(ex, ey, x_f, y_f, cp, sp)
    if s_f == lo or s_f == hi:
        d_f = (-1.0 if d_f < 0.0 else 1.0) * math.sqrt(g_f)
    return d_f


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


@_outer
def _steps(S, tiles, i0, i1, steps, v, vks, cs, grs, g):
    # RK4 steps i0 .. i1 - 1 of every car (rk4's scheme and closedloop._rk4's law)
    for i in range(i0, i1):
        j = 2 * i
        h = steps[i]
        hh = 0.5 * h
        h6 = h / 6.0
        vk1, c1, vk2, c2 = vks[j + 1], cs[j + 1], vks[j + 2], cs[j + 2]
        gr1, gr2 = grs[j + 1], grs[j + 2]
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
                    p5 * hh + x5, p6 * hh + x6, vk1, c1, gr1, v, pa, g)
                s0, s1, s2, s3, s4, s5, s6, _ = _rhs(
                    r0 * hh + x0, r1 * hh + x1, r2 * hh + x2, r3 * hh + x3, r4 * hh + x4,
                    r5 * hh + x5, r6 * hh + x6, vk1, c1, gr1, v, pa, g)
                u0, u1, u2, u3, u4, u5, u6, _ = _rhs(
                    s0 * h + x0, s1 * h + x1, s2 * h + x2, s3 * h + x3, s4 * h + x4,
                    s5 * h + x5, s6 * h + x6, vk2, c2, gr2, v, pa, g)
                x0 = ((r0 + s0) * 2.0 + p0 + u0) * h6 + x0
                x1 = ((r1 + s1) * 2.0 + p1 + u1) * h6 + x1
                x2 = ((r2 + s2) * 2.0 + p2 + u2) * h6 + x2
                x3 = ((r3 + s3) * 2.0 + p3 + u3) * h6 + x3
                x4 = ((r4 + s4) * 2.0 + p4 + u4) * h6 + x4
                x5 = ((r5 + s5) * 2.0 + p5 + u5) * h6 + x5
                x6 = ((r6 + s6) * 2.0 + p6 + u6) * h6 + x6
                q0, q1, q2, q3, q4, q5, q6, d = _rhs(x0, x1, x2, x3, x4, x5, x6, vk2, c2, gr2,
                                                     v, pa, g)
                S[o], S[o + _W], S[o + 2 * _W], S[o + 3 * _W] = x0, x1, x2, x3
                S[o + 4 * _W], S[o + 5 * _W], S[o + 6 * _W] = x4, x5, x6
                S[k], S[k + _W], S[k + 2 * _W], S[k + 3 * _W] = q0, q1, q2, q3
                S[k + 4 * _W], S[k + 5 * _W], S[k + 6 * _W] = q4, q5, q6
                S[o + _D * _W] = d


@_inner
def _max(acc, value):
    # np.maximum's: nan propagates (a select, which the lanes vectorise)
    return acc if (acc >= value) | (acc != acc) else value


@_inner
def _lane(S, o, dt, join_gap, local_range, join_margin, every):
    # one car's metrics at an output sample but the cross-track error's; whether it is
    # flagged (its error is then measured by _handed)
    vy, r, ey, ex = S[o], S[o + _W], S[o + 2 * _W], S[o + 4 * _W]
    d = S[o + _D * _W]
    a_y = abs(S[o + _AY * _W] * vy + S[o + (_AY + 1) * _W] * r + S[o + (_AY + 2) * _W] * d)
    S[o + _MAX_D * _W] = _max(S[o + _MAX_D * _W], abs(d))
    S[o + _MAX_RATE * _W] = _max(S[o + _MAX_RATE * _W], abs(d - S[o + _DP * _W]) / dt)
    S[o + _MAX_AY * _W] = _max(S[o + _MAX_AY * _W], a_y)
    S[o + _DP * _W] = d
    flag = (every | (abs(ex) > local_range) | (abs(ey) > local_range)
            | (abs(join_gap) <= abs(ex) + join_margin))
    S[o + _FLAG * _W] = 1.0 if flag else 0.0
    return flag


@_inner
def _lane_error(S, o, weight, flag, e):
    # the cross-track error e of a car that is not flagged into its metrics
    e = 0.0 if flag else e
    S[o + _MAX_E * _W] = _max(S[o + _MAX_E * _W], abs(e))
    S[o + _SQ * _W] += weight * (e * e)


@_outer
def _sample(S, tiles, dt, weight, kappa, rate, join_gap, local_range, join_margin, every):
    # The metrics at an output sample, in the lanes (the accumulators start at 0, the
    # previous steer at the first's, dt = inf at the first sample); returns how many cars
    # are flagged: every car when `every` (the last sample), else those off the road or
    # near a join, whose cross-track error _handed measures. On an arc or line the
    # lanes vectorise; on a clothoid the local expansion's cos and sin are calls. (Two
    # loops, not one with a flag: one specialisation of each function, and the arc's loop
    # has no branch to a call.)
    flagged = 0
    if rate == 0.0:
        for t in range(tiles):
            for lane in range(_W):
                o = t * (_R * _W) + lane
                flag = _lane(S, o, dt, join_gap, local_range, join_margin, every)
                _lane_error(S, o, weight, flag, _arc_offset(S[o + 4 * _W], S[o + 2 * _W], kappa))
                flagged += flag
    else:
        for t in range(tiles):
            for lane in range(_W):
                o = t * (_R * _W) + lane
                flag = _lane(S, o, dt, join_gap, local_range, join_margin, every)
                _lane_error(S, o, weight, flag,
                            _local_offset(S[o + 4 * _W], S[o + 2 * _W], kappa, rate))
                flagged += flag
    return flagged


@_inner
def _end_part(ex, ey, ua, ub, kappa, rate, ax, ay, ac, as_, bx, by, bc, bs):
    # _part where its answer is an end of [ua, ub]: which end (0 or 1) and its squared
    # distance, or -1 where it may be inside (a line's or arc's foot, a convex clothoid's
    # minimum) or the convexity bound does not decide: those take _part itself
    ga, fa, da = _ends(ex, ey, ax, ay, ac, as_)
    gb, fb, db = _ends(ex, ey, bx, by, bc, bs)
    ka, kb, ln = kappa + rate * ua, kappa + rate * ub, ub - ua
    spread = 0.25 * max(abs(ka), abs(kb)) * (math.sqrt(ga) + math.sqrt(gb) + ln) * ln
    dm = 0.5 * (da + db)
    c1, c2, c3, c4 = ka * (dm - spread), ka * (dm + spread), kb * (dm - spread), kb * (
        dm + spread)
    hi = max(max(c1, c2), max(c3, c4))
    lo = min(min(c1, c2), min(c3, c4))
    clothoid = rate != 0.0
    inside = (fa < 0.0) & (fb > 0.0) & ((hi < 1.0) | ~clothoid)
    undecided = clothoid & ~(hi < 1.0) & ~(lo > 1.0)
    at = 1 if gb < ga else 0
    at = -1 if inside | undecided else at
    return at, gb if at == 1 else ga


@_outer
def _far_two(ex, ey, w, window):
    # _two_offset where both parts' answers are ends: no trigonometry, no Fresnel
    # integral; nan where _two_offset must decide
    lo, hi, sr, s_j, a_side = w[1], w[2], w[3], w[4], w[5] != 0.0
    at1, g1 = _end_part(ex, ey, w[6], w[7], w[8], w[9], w[10], w[11], w[12], w[13], w[14],
                        w[15], w[16], w[17])
    u1 = w[7] if at1 == 1 else w[6]
    s_f = lo if u1 == -window else (hi if u1 == window else sr + u1)
    x_f, y_f = (w[14], w[15]) if at1 == 1 else (w[10], w[11])
    cp, sp = (w[16], w[17]) if at1 == 1 else (w[12], w[13])
    ok = at1 >= 0
    if math.isfinite(s_j):
        xj, yj, cj, sj = w[18], w[19], w[20], w[21]
        qx = (ex - xj) * cj + (ey - yj) * sj
        qy = (ey - yj) * cj - (ex - xj) * sj
        at2, g2 = _end_part(qx, qy, w[23], w[24], w[25], w[26], w[27], w[28], w[29], w[30],
                            w[31], w[32], w[33], w[34])
        ok = ok & (at2 >= 0)
        if (g2 < g1) | ((g2 == g1) & ~a_side):
            if at2 == 0:
                s_f = s_j if a_side else lo
                x2, y2, cp, sp = w[27], w[28], w[35], w[36]
            else:
                s_f = hi if a_side else s_j
                x2, y2, cp, sp = w[31], w[32], w[37], w[38]
            x_f = xj + x2 * cj - y2 * sj
            y_f = yj + x2 * sj + y2 * cj
    g_f, _, d_f = _ends(ex, ey, x_f, y_f, cp, sp)
    if (s_f == lo) | (s_f == hi):
        d_f = (-1.0 if d_f < 0.0 else 1.0) * math.sqrt(g_f)
    return d_f if ok else np.nan


@_outer
def _far_one(ex, ey, k, window, ends):
    # _window_offset where the answer is an end of the window (the side of e_x), from its
    # poses (ends: tan(|k| w), then x, y, sin, cos of the chord's end at +w and -w); nan
    # where the circle's (a line's) nearest point may be inside
    x = 1.0 - k * ey
    arc = abs(k) > _LINE_KAPPA
    inside = (x > 0.0) & (abs(k * ex) <= x * ends[0]) if arc else abs(ex) <= window
    plus = ex > 0.0
    cx = ends[1] if plus else ends[5]
    cy = ends[2] if plus else ends[6]
    sin = ends[3] if plus else ends[7]
    cos = ends[4] if plus else ends[8]
    dx, dy = ex - cx, ey - cy
    dd = dy * cos - dx * sin
    dd = (-1.0 if dd < 0.0 else 1.0) * math.sqrt(dx * dx + dy * dy)
    return np.nan if inside else dd


@_outer
def _handed(S, nb, m, weight, w, ends, local_range, window, every, defer, nd, scratch,
            stack):
    # The flagged cars of sample m: a far car here, on its window (geometry.frame_windows'
    # column w: one line or arc in closed form; two pieces by their ends, the convexity
    # bound and the bracketed Newton), but not at the last sample (`every`: its heading
    # errors come from numpy); the others into defer (sample, car, e_x, e_y, e_psi) after
    # entry nd. Returns the count.
    kind = w[0]
    for q in range(nb):
        o = (q // _W) * (_R * _W) + q % _W
        if S[o + _FLAG * _W] == 0.0:
            continue
        ey, ep, ex = S[o + 2 * _W], S[o + 3 * _W], S[o + 4 * _W]
        far = abs(ex) > local_range or abs(ey) > local_range
        if far and not every and kind != 2.0:
            # the nearest point a window's end (most cars far off the road): no
            # trigonometry; else the whole path
            if kind == 0.0:
                e = _far_one(ex, ey, w[8], window, ends)
                if math.isnan(e):
                    e = _window_offset(ex, ey, w[8], window)
            else:
                e = _far_two(ex, ey, w, window)
                if math.isnan(e):
                    e = _two_offset(ex, ey, w, window, scratch, stack)
            if not math.isnan(e):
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


def _run_block(S, tiles, nb, n0, n1, substeps, steps, v, vks, cs, grs, g, t, weight, kappa,
               rate, join_gap, windows, ends, defer):
    """Output samples n0 + 1 .. n1 (and n0 when it is 0): the steps and the metrics.

    The points handed to numpy go to ``defer``; their count is returned. The loop over
    the samples is Python's (a call per sample costs microseconds; compiling it with the
    kernels it calls would double their compile time).
    """
    last = t.size - 1
    nd = 0
    reach, margin, window = closedloop.LOCAL_OFFSET_RANGE, closedloop._JOIN_MARGIN, geometry.WINDOW
    scratch, stack = np.empty(2), np.empty((9, _STACK))  # _handed's (allocated here: no
    # np.empty to compile)
    for n in range(n0 - 1 if n0 == 0 else n0, n1):
        if n >= n0:
            _steps(S, tiles, n * substeps, (n + 1) * substeps, steps, v, vks, cs, grs, g)
        m = n + 1
        dt = t[m] - t[m - 1] if m > 0 else np.inf
        every = m == last
        if _sample(S, tiles, dt, weight[m], kappa[m], rate[m], join_gap[m], reach, margin,
                   every):
            nd = _handed(S, nb, m, weight[m], windows[:, m], ends[:, m], reach, window, every,
                         defer, nd, scratch, stack)
    return nd


@_outer
def _first_stage(S, tiles, v, vk, c, gr, g):
    # rk4's first k1 and the steer at stage 0
    for t in range(tiles):
        b = t * (_R * _W)
        for lane in range(_W):
            o = b + lane
            pa = (S[o + _C * _W], S[o + (_C + 1) * _W], S[o + (_C + 2) * _W],
                  S[o + (_C + 3) * _W], S[o + (_C + 4) * _W], S[o + (_C + 5) * _W])
            k = _rhs(S[o], S[o + _W], S[o + 2 * _W], S[o + 3 * _W], S[o + 4 * _W],
                     S[o + 5 * _W], S[o + 6 * _W], vk, c, gr, v, pa, g)
            for i in range(7):
                S[o + (_K + i) * _W] = k[i]
            S[o + _D * _W] = k[7]
            S[o + _DP * _W] = k[7]


def _read_only(a):
    view = np.ascontiguousarray(a, dtype=float).view()
    view.flags.writeable = False
    return view


def _window_ends(kappa, window):
    """The poses of the ends of windows of one line or arc of curvature ``kappa``.

    tan(|kappa| w), then x, y and the sin, cos of the heading of the chord's end at +w and
    at -w, as geometry.project_frame computes them.
    """
    rows = [np.tan(np.minimum(np.abs(kappa) * window, 0.5 * np.pi))]
    for u in (window, -window):
        half = 0.5 * kappa * u
        sh, ch = np.sin(half), np.cos(half)
        ratio = np.where(half == 0.0, 1.0, sh / np.where(half == 0.0, 1.0, half))
        rows += [u * ratio * ch, u * ratio * sh, 2.0 * sh * ch, 1.0 - 2.0 * sh * sh]
    return np.ascontiguousarray(np.nan_to_num(np.array(rows), nan=0.0))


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
    windows = np.ascontiguousarray(geometry.frame_windows(setup.pieces, setup.s_ref))
    ends = _window_ends(windows[8], geometry.WINDOW)
    vks, cs, steps = setup.yaw_rate_ref, setup.delta_ref, setup.steps
    block = max(1, min(_BLOCK_SAMPLES, _DEFER_POINTS // nb))
    defer = np.empty((5, nb * (block + 1)))
    grs = (np.zeros(vks.size) if setup.gravity_roll is None
           else np.ascontiguousarray(setup.gravity_roll, dtype=float))
    # the setup's rows as C-contiguous read-only float views (a copy only where they are
    # not): numba types each layout, dtype and writeable flag apart, each a compile of _steps
    vks, cs, steps, grs = (_read_only(a) for a in (vks, cs, steps, grs))
    _first_stage(S, tiles, v, float(vks[0]), float(cs[0]), float(grs[0]), g)
    last = t.size - 1
    final = None
    for n0 in range(0, last, block):
        n1 = min(n0 + block, last)
        nd = _run_block(S, tiles, nb, n0, n1, setup.substeps, steps, v, vks, cs, grs, g, t, weight,
                        setup.road_kappa, setup.road_rate, setup.join_gap, windows, ends,
                        defer)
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
