r"""An embedded Runge-Kutta pair on Python floats: DOP853 with step control and dense output.

Pure Python for the steps, numpy for the dense output. A trajectory of a few
states costs more in numpy's per-call overhead than in arithmetic, so the
stages are written out on floats (:func:`dop853`); what is vectorised is what
comes after, the interpolant at every output time at once
(:func:`dense_values`).

The method is Dormand and Prince's DOP853 (Hairer, Norsett and Wanner,
*Solving Ordinary Differential Equations I*, Sect. II.10): twelve stages of
order 8, the error estimate of their 5th- and 3rd-order embedded pairs, and
three more stages for the 7th-order continuous extension. The coefficients
are those of Hairer's ``dop853.f`` (as in SciPy's
``scipy/integrate/_ivp/dop853_coefficients.py``, BSD-3). The step
control is the standard one: the error norm is the root mean square over
the states of ``err / (atol + rtol max(|y_n|, |y_{n+1}|))``, and the step
grows or shrinks by :math:`0.9\,\mathrm{err}^{-1/8}` within [0.2, 10].

The stage arithmetic is generated once per number of states from the
coefficient tables (:func:`_stepper`): written out, a step costs about a
third of a loop over the tables.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["DenseSteps", "Steps", "concatenate", "dense_values", "dop853"]

_C = (0.0, 0.526001519587677318785587544488e-01, 0.789002279381515978178381316732e-01,
      0.118350341907227396726757197510, 0.281649658092772603273242802490,
      0.333333333333333333333333333333, 0.25, 0.307692307692307692307692307692,
      0.651282051282051282051282051282, 0.6, 0.857142857142857142857142857142, 1.0, 1.0,
      0.1, 0.2, 0.777777777777777777777777777778)

#: Nonzero A[i][j] of the 16 stages (12 of the method, the solution, 3 of the interpolant).
_A = {
    1: {0: 5.26001519587677318785587544488e-2},
    2: {0: 1.97250569845378994544595329183e-2, 1: 5.91751709536136983633785987549e-2},
    3: {0: 2.95875854768068491816892993775e-2, 2: 8.87627564304205475450678981324e-2},
    4: {0: 2.41365134159266685502369798665e-1, 2: -8.84549479328286085344864962717e-1,
        3: 9.24834003261792003115737966543e-1},
    5: {0: 3.7037037037037037037037037037e-2, 3: 1.70828608729473871279604482173e-1,
        4: 1.25467687566822425016691814123e-1},
    6: {0: 3.7109375e-2, 3: 1.70252211019544039314978060272e-1,
        4: 6.02165389804559606850219397283e-2, 5: -1.7578125e-2},
    7: {0: 3.70920001185047927108779319836e-2, 3: 1.70383925712239993810214054705e-1,
        4: 1.07262030446373284651809199168e-1, 5: -1.53194377486244017527936158236e-2,
        6: 8.27378916381402288758473766002e-3},
    8: {0: 6.24110958716075717114429577812e-1, 3: -3.36089262944694129406857109825,
        4: -8.68219346841726006818189891453e-1, 5: 2.75920996994467083049415600797e1,
        6: 2.01540675504778934086186788979e1, 7: -4.34898841810699588477366255144e1},
    9: {0: 4.77662536438264365890433908527e-1, 3: -2.48811461997166764192642586468,
        4: -5.90290826836842996371446475743e-1, 5: 2.12300514481811942347288949897e1,
        6: 1.52792336328824235832596922938e1, 7: -3.32882109689848629194453265587e1,
        8: -2.03312017085086261358222928593e-2},
    10: {0: -9.3714243008598732571704021658e-1, 3: 5.18637242884406370830023853209,
         4: 1.09143734899672957818500254654, 5: -8.14978701074692612513997267357,
         6: -1.85200656599969598641566180701e1, 7: 2.27394870993505042818970056734e1,
         8: 2.49360555267965238987089396762, 9: -3.0467644718982195003823669022},
    11: {0: 2.27331014751653820792359768449, 3: -1.05344954667372501984066689879e1,
         4: -2.00087205822486249909675718444, 5: -1.79589318631187989172765950534e1,
         6: 2.79488845294199600508499808837e1, 7: -2.85899827713502369474065508674,
         8: -8.87285693353062954433549289258, 9: 1.23605671757943030647266201528e1,
         10: 6.43392746015763530355970484046e-1},
    12: {0: 5.42937341165687622380535766363e-2, 5: 4.45031289275240888144113950566,
         6: 1.89151789931450038304281599044, 7: -5.8012039600105847814672114227,
         8: 3.1116436695781989440891606237e-1, 9: -1.52160949662516078556178806805e-1,
         10: 2.01365400804030348374776537501e-1, 11: 4.47106157277725905176885569043e-2},
    13: {0: 5.61675022830479523392909219681e-2, 6: 2.53500210216624811088794765333e-1,
         7: -2.46239037470802489917441475441e-1, 8: -1.24191423263816360469010140626e-1,
         9: 1.5329179827876569731206322685e-1, 10: 8.20105229563468988491666602057e-3,
         11: 7.56789766054569976138603589584e-3, 12: -8.298e-3},
    14: {0: 3.18346481635021405060768473261e-2, 5: 2.83009096723667755288322961402e-2,
         6: 5.35419883074385676223797384372e-2, 7: -5.49237485713909884646569340306e-2,
         10: -1.08347328697249322858509316994e-4, 11: 3.82571090835658412954920192323e-4,
         12: -3.40465008687404560802977114492e-4, 13: 1.41312443674632500278074618366e-1},
    15: {0: -4.28896301583791923408573538692e-1, 5: -4.69762141536116384314449447206,
         6: 7.68342119606259904184240953878, 7: 4.06898981839711007970213554331,
         8: 3.56727187455281109270669543021e-1, 12: -1.39902416515901462129418009734e-3,
         13: 2.9475147891527723389556272149, 14: -9.15095847217987001081870187138},
}
#: The 5th-order error estimate (the 8th-order solution minus an embedded one), by stage.
_E5 = {0: 0.1312004499419488073250102996e-1, 5: -0.1225156446376204440720569753e+1,
       6: -0.4957589496572501915214079952, 7: 0.1664377182454986536961530415e+1,
       8: -0.3503288487499736816886487290, 9: 0.3341791187130174790297318841,
       10: 0.8192320648511571246570742613e-1, 11: -0.2235530786388629525884427845e-1}
#: The 3rd-order one: the solution's weights less these.
_E3_LESS = {0: 0.244094488188976377952755905512, 8: 0.733846688281611857341361741547,
            11: 0.220588235294117647058823529412e-1}
#: Rows 4-7 of the interpolant (the first three follow from the step's ends), by stage.
_D = np.zeros((4, 16))
for _row, _coefs in enumerate((
        {0: -0.84289382761090128651353491142e+1, 5: 0.56671495351937776962531783590,
         6: -0.30689499459498916912797304727e+1, 7: 0.23846676565120698287728149680e+1,
         8: 0.21170345824450282767155149946e+1, 9: -0.87139158377797299206789907490,
         10: 0.22404374302607882758541771650e+1, 11: 0.63157877876946881815570249290,
         12: -0.88990336451333310820698117400e-1, 13: 0.18148505520854727256656404962e+2,
         14: -0.91946323924783554000451984436e+1, 15: -0.44360363875948939664310572000e+1},
        {0: 0.10427508642579134603413151009e+2, 5: 0.24228349177525818288430175319e+3,
         6: 0.16520045171727028198505394887e+3, 7: -0.37454675472269020279518312152e+3,
         8: -0.22113666853125306036270938578e+2, 9: 0.77334326684722638389603898808e+1,
         10: -0.30674084731089398182061213626e+2, 11: -0.93321305264302278729567221706e+1,
         12: 0.15697238121770843886131091075e+2, 13: -0.31139403219565177677282850411e+2,
         14: -0.93529243588444783865713862664e+1, 15: 0.35816841486394083752465898540e+2},
        {0: 0.19985053242002433820987653617e+2, 5: -0.38703730874935176555105901742e+3,
         6: -0.18917813819516756882830838328e+3, 7: 0.52780815920542364900561016686e+3,
         8: -0.11573902539959630126141871134e+2, 9: 0.68812326946963000169666922661e+1,
         10: -0.10006050966910838403183860980e+1, 11: 0.77771377980534432092869265740,
         12: -0.27782057523535084065932004339e+1, 13: -0.60196695231264120758267380846e+2,
         14: 0.84320405506677161018159903784e+2, 15: 0.11992291136182789328035130030e+2},
        {0: -0.25693933462703749003312586129e+2, 5: -0.15418974869023643374053993627e+3,
         6: -0.23152937917604549567536039109e+3, 7: 0.35763911791061412378285349910e+3,
         8: 0.93405324183624310003907691704e+2, 9: -0.37458323136451633156875139351e+2,
         10: 0.10409964950896230045147246184e+3, 11: 0.29840293426660503123344363579e+2,
         12: -0.43533456590011143754432175058e+2, 13: 0.96324553959188282948394950600e+2,
         14: -0.39177261675615439165231486172e+2, 15: -0.14972683625798562581422125276e+3})):
    for _j, _v in _coefs.items():
        _D[_row, _j] = _v
del _row, _coefs, _j, _v

#: Step growth and shrink bounds, safety factor and exponent of the step control.
_SAFETY, _MIN_FACTOR, _MAX_FACTOR, _EXPONENT = 0.9, 0.2, 10.0, -1.0 / 8.0
_STEPPERS: dict = {}


class _Zeros(dict):
    """The three interpolant stages of a step computed without them (zeros: finite)."""

    def __missing__(self, n):
        self[n] = value = ((0.0,) * n,) * 3
        return value


_NO_EXTRA = _Zeros()


def _combination(weights: dict, comp: int) -> str:
    """``(w0*k0_c + w3*k3_c + ...)``: one component of a weighted sum of stages, as source."""
    return "(" + " + ".join(f"{w!r}*k{j}_{comp}" for j, w in weights.items()) + ")"


def _stepper(n: int):
    """The step and the interpolant's three stages for ``n`` states, written out once.

    ``step(rhs, t, h, y, k0, atol, rtol) -> (y_new, k_new, err, stages)`` takes one
    step from ``t`` (``k0 = rhs(t, *y)``, the last derivative of the step before),
    ``stages`` the 13 derivatives (the last at ``y_new``); ``extra(rhs, t, h, y,
    stages)`` gives the interpolant's three more.
    """
    hit = _STEPPERS.get(n)
    if hit is not None:
        return hit
    comps = range(n)

    def unpack(name, j):
        return ", ".join(f"{name}{j}_{c}" if name == "k" else f"y_{c}" for c in comps)

    def stage(i):
        args = ", ".join(f"y_{c} + h*{_combination(_A[i], c)}" for c in comps)
        return f"    {unpack('k', i)}, = rhs(t + {_C[i]!r}*h, {args})"

    step = ["def step(rhs, t, h, y, k0, atol, rtol):",
            f"    {unpack('y', 0)}, = y", f"    {unpack('k', 0)}, = k0"]
    step += [stage(i) for i in range(1, 12)]
    step += [f"    n_{c} = y_{c} + h*{_combination(_A[12], c)}" for c in comps]
    step.append(f"    {unpack('k', 12)}, = rhs(t + h, {', '.join(f'n_{c}' for c in comps)})")
    e3 = {j: _A[12].get(j, 0.0) - _E3_LESS.get(j, 0.0) for j in range(12)}
    for c in comps:
        step.append(f"    s = atol[{c}] + rtol*max(abs(y_{c}), abs(n_{c}))")
        step.append(f"    e5_{c} = {_combination(_E5, c)}/s")
        step.append(f"    e3_{c} = {_combination(e3, c)}/s")
    step.append("    err5 = " + " + ".join(f"e5_{c}*e5_{c}" for c in comps))
    step.append("    err3 = " + " + ".join(f"e3_{c}*e3_{c}" for c in comps))
    step.append("    denom = err5 + 0.01*err3")
    step.append(f"    err = abs(h)*err5/math.sqrt(denom*{n}) if denom > 0.0 else 0.0")
    ks = ", ".join(f"({unpack('k', j)},)" for j in range(13))
    step.append(f"    return ({', '.join(f'n_{c}' for c in comps)},), "
                f"({unpack('k', 12)},), err, ({ks})")
    extra = ["def extra(rhs, t, h, y, stages):", f"    {unpack('y', 0)}, = y"]
    extra += [f"    {unpack('k', j)}, = stages[{j}]" for j in range(13)]
    extra += [stage(i) for i in range(13, 16)]
    extra.append(f"    return ({', '.join(f'({unpack(chr(107), j)},)' for j in range(13, 16))})")
    scope = {"math": math}
    exec(compile("\n".join(step) + "\n\n" + "\n".join(extra) + "\n",  # noqa: S102
                 f"<lazyveh_ctrl.core.embedded dop853, {n} states>", "exec"), scope)
    _STEPPERS[n] = hit = (scope["step"], scope["extra"])
    return hit


class DenseSteps:
    """The accepted steps of :func:`dop853` with their interpolants (numpy arrays).

    Attributes
    ----------
    t : ndarray, shape (n_steps,)
        Start of each step [s].
    h : ndarray, shape (n_steps,)
        Its length [s].
    y : ndarray, shape (n_steps, n)
        State at its start.
    F : ndarray, shape (n_steps, 7, n)
        The coefficients of its 7th-order interpolant
        (:func:`dense_values`).
    """

    def __init__(self, t, h, y, F):
        self.t, self.h, self.y, self.F = t, h, y, F


def dop853(rhs, t0: float, t1: float, y0, *, rtol: float, atol, h0: float | None = None,
           max_steps: int = 100_000, check=None, into: Steps | None = None,
           dense: bool = True):
    r"""Integrate ``dy/dt = rhs(t, *y)`` from ``t0`` to ``t1`` by DOP853 on Python floats.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, y_0, ..., y_{n-1}) -> tuple`` of ``n`` floats.
    t0, t1 : float
        The interval [s], ``t1 > t0``; the last step ends on ``t1``.
    y0 : sequence of float
        The state at ``t0``.
    rtol : float
        Relative tolerance of the local error.
    atol : sequence of float
        Absolute tolerance of each state.
    h0 : float, optional
        First step to try [s]; default Hairer's starting-step estimate (one more
        evaluation of ``rhs``).
    max_steps : int
        Most steps (accepted or rejected) before RuntimeError.
    check : callable, optional
        ``check(t, y)`` after every accepted step, and on a step whose error
        is not finite (a divergence guard that raises).
    into : Steps, optional
        Collect the accepted steps there (several intervals in a row, for
        one :meth:`Steps.dense` of them all) and return None for ``steps``.
    dense : bool
        Compute the interpolant's three stages (False where no output time
        lies inside a step: the interpolant is then exact only at the steps'
        starts).

    Returns
    -------
    steps : DenseSteps or None
        The accepted steps and their interpolants (None with ``into``).
    y1 : tuple of float
        The state at ``t1``.
    h_next : float
        The step the control proposes next [s] (to start a following interval with).

    Raises
    ------
    RuntimeError
        More than ``max_steps`` steps, or the step fell below rounding of ``t``.
    """
    n = len(y0)
    step, extra = _stepper(n)
    y = tuple(float(q) for q in y0)
    atol = tuple(float(a) for a in atol)
    k = tuple(rhs(t0, *y))
    span = t1 - t0
    if h0 is None:
        h0 = _initial_step(rhs, t0, y, k, span, rtol, atol)
    h = min(float(h0), span)
    t = t0
    acc = Steps() if into is None else into
    ts, hs, ys, stages = acc.t, acc.h, acc.y, acc.stages
    rejected = False
    for _ in range(max_steps):
        # the last step ends on t1; one that would leave a sliver of the interval
        # (under 1e-3 of itself, as rounding of t + h can) is stretched to t1
        last = t + h * (1.0 + 1e-3) >= t1
        if last:
            h = t1 - t
        if h <= 10 * abs(math.nextafter(t, math.inf) - t):
            raise RuntimeError(f"dop853: the step fell to {h:.3g} s at t = {t:.6g} s")
        y_new, k_new, err, ks = step(rhs, t, h, y, k, atol, rtol)
        if err < 1.0:
            factor = _MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR, _SAFETY * err**_EXPONENT)
            if rejected:
                factor = min(1.0, factor)
            ts.append(t)
            hs.append(h)
            ys.append(y)
            stages.append(ks + (extra(rhs, t, h, y, ks) if dense else _NO_EXTRA[n]))
            t = t1 if last else t + h
            y, k = y_new, k_new
            if check is not None:
                check(t, y)
            h_next = h * factor
            if last:
                return (acc.dense(y) if into is None else None), y, h_next
            h = h_next
            rejected = False
        else:
            if check is not None and not err < math.inf:  # nan or inf: what grew
                check(t + h, y_new)
            h *= max(_MIN_FACTOR, _SAFETY * err**_EXPONENT) if err < math.inf else _MIN_FACTOR
            rejected = True
    raise RuntimeError(f"dop853: more than {max_steps} steps from t = {t0:.6g} to "
                       f"{t1:.6g} s")


def _norm(values, scale) -> float:
    """Root mean square of values/scale."""
    return math.sqrt(sum((v / s) ** 2 for v, s in zip(values, scale, strict=True))
                     / len(scale))


def _initial_step(rhs, t0, y, k, span, rtol, atol) -> float:
    """Hairer's starting step (Solving ODEs I, Sect. II.4) for an 8th-order method."""
    scale = [a + abs(q) * rtol for q, a in zip(y, atol, strict=True)]
    d0, d1 = _norm(y, scale), _norm(k, scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, span)
    k1 = rhs(t0 + h0, *(q + h0 * f for q, f in zip(y, k, strict=True)))
    d2 = _norm([a - b for a, b in zip(k1, k, strict=True)], scale) / h0
    h1 = (max(1e-6, h0 * 1e-3) if d1 <= 1e-15 and d2 <= 1e-15
          else (0.01 / max(d1, d2)) ** (1.0 / 8.0))
    return min(100 * h0, h1, span)


class Steps:
    """Accepted steps of :func:`dop853` as they come (Python lists), for one :meth:`dense`."""

    def __init__(self):
        self.clear()

    def __len__(self) -> int:
        return len(self.t)

    def clear(self) -> None:
        """Forget the steps (their samples are written)."""
        self.t, self.h, self.y, self.stages = [], [], [], []

    def dense(self, y_end) -> DenseSteps:
        """The steps with their interpolants; ``y_end`` is the state at the last one's end."""
        return _dense(self.t, self.h, self.y, self.stages, y_end)


def _dense(ts, hs, ys, stages, y_end) -> DenseSteps:
    """The interpolants' coefficients of all steps at once (Hairer's ``contd8``)."""
    t, h = np.array(ts), np.array(hs)
    y0 = np.array(ys)                                          # (steps, n)
    k = np.array(stages)                                       # (steps, 16, n)
    y1 = np.append(y0[1:], np.array(y_end)[None], axis=0)
    dy = y1 - y0
    F = np.empty((t.size, 7, y0.shape[1]))
    hk = h[:, None]
    F[:, 0] = dy
    F[:, 1] = hk * k[:, 0] - dy
    F[:, 2] = 2 * dy - hk * (k[:, 12] + k[:, 0])
    F[:, 3:] = h[:, None, None] * np.einsum("dj,sjn->sdn", _D, k)
    return DenseSteps(t, h, y0, F)


def dense_values(steps: DenseSteps, times, which=None) -> np.ndarray:
    r"""The interpolated states at ``times`` (vectorised over all of them).

    Parameters
    ----------
    steps : DenseSteps
        From :func:`dop853`, or several concatenated in time
        (:func:`concatenate`).
    times : array_like, shape (m,)
        Times [s] within the steps, increasing.
    which : array_like of int, shape (m,), optional
        The step of each time (default: the last step starting at or before it).

    Returns
    -------
    ndarray, shape (n, m)

    Notes
    -----
    With :math:`\theta = (t - t_i)/h_i` the interpolant of step :math:`i` is
    :math:`y_i + \theta(F_0 + (1 - \theta)(F_1 + \theta(F_2 + (1 - \theta)(F_3
    + \theta(F_4 + (1 - \theta)(F_5 + \theta F_6))))))`: :math:`y_i` at
    :math:`\theta = 0`, :math:`y_i + F_0 = y_{i+1}` at :math:`\theta = 1`.
    """
    times = np.asarray(times, dtype=float)
    if which is None:
        which = np.clip(np.searchsorted(steps.t, times, side="right") - 1, 0, steps.t.size - 1)
    theta = ((times - steps.t[which]) / steps.h[which])[:, None]
    F = steps.F[which]
    out = F[:, 6] * theta
    for i in range(5, -1, -1):
        out += F[:, i]
        out *= theta if i % 2 == 0 else 1.0 - theta
    out += steps.y[which]
    return out.T


def concatenate(parts) -> DenseSteps:
    """The steps of consecutive :func:`dop853` intervals as one :class:`DenseSteps`."""
    return DenseSteps(*(np.concatenate([getattr(p, a) for p in parts])
                        for a in ("t", "h", "y", "F")))
