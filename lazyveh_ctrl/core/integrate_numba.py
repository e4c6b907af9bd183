r"""The compiled twin of the fast engine's varying-speed path (``kernel="numba"``).

:func:`lazyveh_ctrl.core.integrate.simulate_path` with ``kernel="numba"`` runs a
batch at a varying speed here: per car, the sixth-order Magnus step maps of
its distinct steps (the operations of ``integrate._lpv_omega`` and
``integrate._structured_rows`` on floats), then one loop over the internal
steps that makes the step recursion of ``(v_y, r, psi)`` and the order-6
Hermite quadrature of ``X, Y`` (eqs. 1.52-1.53; ``integrate._positions_lpv6``
summed step by step) together, without the numpy kernel's passes over
memory. Each car's operations do not depend on the others', so a car gives
the same numbers in any batch and alone. The numpy kernel stays the
reference (the two agree to about 1e-14 relative, ``tests/test_core_integrate.py``)
and the default.

Importing this module imports numba (:func:`lazyveh_ctrl.core.accel.numba_module`,
with its cache in a temporary folder); ``integrate`` imports it only when
``kernel="numba"`` is asked for, and the functions compile on their first call
(or load from numba's cache).
"""

from __future__ import annotations

import math

import numpy as np

from lazyveh_ctrl.core.accel import numba_module

numba = numba_module()

__all__ = ["varying_batch"]

# A function only compiled code calls has no Python or C wrapper, and none is numba-IR
# inlined (retyped at each call site; LLVM inlines them): less to compile on a fresh cache.
_inner = numba.njit(cache=True, nogil=True, error_model="numpy", no_cfunc_wrapper=True,
                    no_cpython_wrapper=True)

_R15 = math.sqrt(15.0)
_G0, _G2 = 0.5 - _R15 / 10.0, 0.5 + _R15 / 10.0
#: 1 / k! for k <= 17 (integrate._INV_FACT, the Taylor series of the step exponentials).
_INV_FACT = 1.0 / np.cumprod(np.r_[1.0, np.arange(1.0, 18.0)])


@_inner
def _comm(a0, a1, a2, a3, b0, b1, b2, b3):
    d = a1 * b2 - a2 * b1
    ad, bd = a0 - a3, b0 - b3
    return d, ad * b1 - a1 * bd, a2 * bd - ad * b2, -d


@_inner
def _step_map(c, va, vb, h, inv_fact, out):
    """Rows ``(v_y, r, psi)`` of one step map into ``out`` (12,); False if the step is stiff.

    ``c`` is the car's ``speed_coefficients`` (6,). ``out`` holds the 2x2 block, the psi
    row's ``(v_y, r)`` entries and the ``delta``, ``delta_dot`` columns of the three rows:
    ``(m00, m01, m10, m11, q0, q1, d0, d1, d2, e0, e1, e2)``.
    """
    p00, p01, p10, p11, b0, b1 = c[0], c[1], c[2], c[3], c[4], c[5]
    dvab = vb - va
    v1, v2, v3 = va + _G0 * dvab, va + 0.5 * dvab, va + _G2 * dvab
    f1, f2, f3 = 1.0 / v1, 1.0 / v2, 1.0 / v3
    hf, hv = h * f2, h * v2
    k2, k3 = _R15 / 3.0 * h, 10.0 / 3.0 * h
    xf, xv = k2 * (f3 - f1), k2 * (v3 - v1)
    yf, yv = k3 * (f3 - 2.0 * f2 + f1), k3 * (v3 - 2.0 * v2 + v1)
    s1 = hv * xf - hf * xv
    k00, k01 = -p10, p00 - p11
    pb0, pb1 = p00 * b0 + p01 * b1, p10 * b0 + p11 * b1
    m0, m1_, m2, m3 = p00 * hf, p01 * hf - hv, p10 * hf, p11 * hf
    x0, x1, x2, x3 = p00 * xf, p01 * xf - xv, p10 * xf, p11 * xf
    xb0, xb1 = xf * pb0 - xv * b1, xf * pb1
    cp, ce = 2.0 * yf, 2.0 * yv
    w0, w1 = p00 * cp + k00 * s1, p01 * cp - ce + k01 * s1
    w2, w3 = p10 * cp, p11 * cp - k00 * s1
    d0, d1, d2, d3 = _comm(m0, m1_, m2, m3, w0, w1, w2, w3)
    t0, t1, t2, t3 = x0 - d0 / 60.0, x1 - d1 / 60.0, x2 - d2 / 60.0, x3 - d3 / 60.0
    h60 = h / 60.0
    tf00 = ((m0 * xb0 + m1_ * xb1) + (w0 * b0 + w1 * b1)) * h60
    tf01 = ((m2 * xb0 + m3 * xb1) + (w2 * b0 + w3 * b1)) * h60
    hh60 = h * h60
    tf10, tf11 = xb0 * -hh60, xb1 * -hh60
    tq0 = ((x2 * m0 + x3 * m2) - w2) * h60
    tq1 = ((x2 * m1_ + x3 * m3) - w3) * h60
    tg0 = xb1 * (2.0 * hh60)
    s240 = 1.0 / 240.0
    cp, ce, ck = (-20.0 * hf - yf) * s240, (-20.0 * hv - yv) * s240, s1 * s240
    sm0, sm1 = p00 * cp + k00 * ck, p01 * cp - ce + k01 * ck
    sm2, sm3 = p10 * cp, p11 * cp - k00 * ck
    h240 = h * s240
    sf0, sf1 = (20.0 * b0 + xb0) * -h240, (20.0 * b1 + xb1) * -h240
    sq0, sq1 = x2 * h240, x3 * h240 - 20.0 * h240
    st0, st1, st2, st3 = _comm(sm0, sm1, sm2, sm3, t0, t1, t2, t3)
    stf00 = (sm0 * tf00 + sm1 * tf01) - (t0 * sf0 + t1 * sf1)
    stf01 = (sm2 * tf00 + sm3 * tf01) - (t2 * sf0 + t3 * sf1)
    stf10 = (sm0 * tf10 + sm1 * tf11) + (20.0 * h240) * tf00
    stf11 = (sm2 * tf10 + sm3 * tf11) + (20.0 * h240) * tf01
    stq0 = (sq0 * t0 + sq1 * t2) - (tq0 * sm0 + tq1 * sm2)
    stq1 = (sq0 * t1 + sq1 * t3) - (tq0 * sm1 + tq1 * sm3)
    g0 = (sq0 * tf00 + sq1 * tf01) - (tq0 * sf0 + tq1 * sf1)
    g1 = (sq0 * tf10 + sq1 * tf11) + (20.0 * h240) * tg0
    cp, ce = hf + yf / 12.0, hv + yv / 12.0
    o0, o1, o2, o3 = p00 * cp + st0, (p01 * cp - ce) + st1, p10 * cp + st2, p11 * cp + st3
    f00, f01 = h * b0 + stf00, h * b1 + stf01
    f10, f11 = stf10, stf11
    q0, q1 = stq0, h + stq1
    if max(abs(o0) + abs(o1), abs(o2) + abs(o3)) > 1.0:
        return False
    # phi_j(M) = alpha_j I + beta_j M (integrate._structured_rows)
    tau, det = o0 + o3, o0 * o3 - o1 * o2
    alpha, beta = inv_fact[17], 0.0
    for k in range(16, 3, -1):
        alpha, beta = inv_fact[k] - beta * det, alpha + beta * tau
    a3, c3 = inv_fact[3] - det * beta, alpha + tau * beta
    a2, c2 = inv_fact[2] - det * c3, a3 + tau * c3
    a1, c1 = inv_fact[1] - det * c2, a2 + tau * c2
    a0, c0 = inv_fact[0] - det * c1, a1 + tau * c1
    mf00, mf01 = o0 * f00 + o1 * f01, o2 * f00 + o3 * f01
    mf10, mf11 = o0 * f10 + o1 * f11, o2 * f10 + o3 * f11
    qm0, qm1 = q0 * o0 + q1 * o2, q0 * o1 + q1 * o3
    out[0] = a0 + c0 * o0
    out[1] = c0 * o1
    out[2] = c0 * o2
    out[3] = a0 + c0 * o3
    out[4] = a1 * q0 + c1 * qm0
    out[5] = a1 * q1 + c1 * qm1
    out[6] = a1 * f00 + c1 * mf00
    out[7] = a1 * f01 + c1 * mf01
    out[9] = (a1 * f10 + c1 * mf10) + h * (a2 * f00 + c2 * mf00)
    out[10] = (a1 * f11 + c1 * mf11) + h * (a2 * f01 + c2 * mf01)
    qf0, qf1 = q0 * f00 + q1 * f01, q0 * f10 + q1 * f11
    qmf0, qmf1 = qm0 * f00 + qm1 * f01, qm0 * f10 + qm1 * f11
    out[8] = (a2 * qf0 + c2 * qmf0) + g0
    out[11] = (a2 * qf1 + c2 * qmf1) + g1 + h * ((a3 * qf0 + c3 * qmf0) + g0 / 2.0)
    return True


@_inner
def _point(c, v, d, vy, r, psi):
    """The quadrature's values at one point: f, the slope-free f' and f'', E and J."""
    p00, p01, p10, p11, b0, b1 = c[0], c[1], c[2], c[3], c[4], c[5]
    inv = 1.0 / v
    u = p00 * vy + p01 * r
    vy1 = u * inv - v * r + b0 * d
    r1 = (p10 * vy + p11 * r) * inv + b1 * d
    g = (p00 * vy1 + p01 * r1) * inv - v * r1
    q = 2.0 * r - (u * inv * inv + r)
    c1 = -((r * v + 2.0 * vy1) * r + r1 * vy)
    c2 = r1 * v + g - r * r * vy
    dr, di = -(r * vy), r * v + vy1
    co, si = math.cos(psi), math.sin(psi)
    return (co * v - si * vy, si * v + co * vy, co * dr - si * di, si * dr + co * di,
            co * c1 - si * c2, si * c1 + co * c2, co, si, co * q, si * q)


def varying_batch(coef, vx, de, h, x0, first, key, keep, inv_fact, out, lo, hi):
    """Cars ``lo:hi`` of a batch at a varying speed into ``out`` (n, 5, n_t).

    ``coef`` (1 or n, 6) the cars' ``speed_coefficients``, ``vx, de`` (1 or n, n_f) on
    the internal grid, ``h`` (n_f - 1,) its steps, ``x0`` (n, 5); step ``k``'s map is
    the map of the distinct step ``key[k]``, first met at step ``first[key[k]]``
    (with per-car speeds every step is its own); ``keep`` the internal points that
    are samples. Returns per car True if a step was too stiff for the Taylor series
    (its generator's 2x2 block of infinity norm > 1): that car is left for the numpy
    kernel (scipy's ``expm``).
    """
    maps = np.empty((first.size, 12))
    stiff = np.zeros(hi - lo, dtype=np.bool_)
    # the inputs as read-only views (no copy), whatever the caller's flags: numba types a
    # read-only array apart from a writeable one, and each kind would compile again
    _varying_batch(*(_read_only(a) for a in (coef, vx, de, h, x0, first, key, keep, inv_fact)),
                   out, lo, hi, maps, stiff)
    return stiff


def _read_only(a):
    view = a.view()
    view.flags.writeable = False
    return view


@numba.njit(cache=True, nogil=True, error_model="numpy", no_cfunc_wrapper=True)
def _varying_batch(coef, vx, de, h, x0, first, key, keep, inv_fact, out, lo, hi, maps, stiff):
    # varying_batch's loop; maps (n_keys, 12) and stiff (hi - lo,) are its scratch and
    # answer (allocated by the caller: no np.empty to compile)
    n_s, n_keys = h.size, first.size
    for i in range(lo, hi):
        c = coef[i if coef.shape[0] > 1 else 0]
        v = vx[i if vx.shape[0] > 1 else 0]
        d = de[i if de.shape[0] > 1 else 0]
        ok = True
        for j in range(n_keys):
            k = first[j]
            if not _step_map(c, v[k], v[k + 1], h[k], inv_fact, maps[j]):
                ok = False
                break
        if not ok:
            stiff[i - lo] = True
            continue
        b0 = c[4]
        vy, r, zx, zy, psi = x0[i, 0], x0[i, 1], x0[i, 2], x0[i, 3], x0[i, 4]
        fx, fy, dx, dy, sx, sy, ex, ey, jx, jy = _point(c, v[0], d[0], vy, r, psi)
        s = 0
        if keep[0] == 0:
            out[i, 0, 0], out[i, 1, 0], out[i, 2, 0] = vy, r, zx
            out[i, 3, 0], out[i, 4, 0] = zy, psi
            s = 1
        for k in range(n_s):
            m = maps[key[k]]
            hk = h[k]
            dk = d[k]
            sd = (d[k + 1] - dk) / hk
            sv = (v[k + 1] - v[k]) / hk
            vy, r, psi = (m[0] * vy + m[1] * r + m[6] * dk + m[9] * sd,
                          m[2] * vy + m[3] * r + m[7] * dk + m[10] * sd,
                          psi + m[4] * vy + m[5] * r + m[8] * dk + m[11] * sd)
            gx, gy, hx, hy, tx, ty, ux, uy, kx, ky = _point(c, v[k + 1], d[k + 1], vy, r, psi)
            h2, h3 = hk * hk / 10.0, hk * hk * hk / 120.0
            zx += (0.5 * hk * (fx + gx) + h2 * (dx - hx) + h3 * (sx + tx)
                   + sv * (h2 * (ex - ux) - h3 * (jy + ky)) - sd * h3 * b0 * (ey + uy))
            zy += (0.5 * hk * (fy + gy) + h2 * (dy - hy) + h3 * (sy + ty)
                   + sv * (h2 * (ey - uy) + h3 * (jx + kx)) + sd * h3 * b0 * (ex + ux))
            fx, fy, dx, dy, sx, sy, ex, ey, jx, jy = gx, gy, hx, hy, tx, ty, ux, uy, kx, ky
            if s < keep.size and keep[s] == k + 1:
                out[i, 0, s], out[i, 1, s], out[i, 2, s] = vy, r, zx
                out[i, 3, s], out[i, 4, s] = zy, psi
                s += 1
