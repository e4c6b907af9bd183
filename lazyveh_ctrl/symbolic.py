r"""Symbolic derivation of the linear bicycle model with sympy.

Everything here is derived, from the linear tire law up; nothing is typed in
as a finished formula:

1. tire side-slip angles and lateral forces, eqs. (1.2)-(1.6);
2. the force system :math:`F_y, M_z` and its coefficients
   :math:`C_r, C_\beta, C_\delta, D_r, D_\beta, D_\delta`, eqs. (1.7)-(1.8);
3. the equations of motion and the state space, eqs. (1.12)-(1.14), with the
   outputs ``v_y, r, beta, a_y, kappa`` (eqs. 1.19, 1.70, 1.38);
4. the transfer functions :math:`G(s) = C (sI - A)^{-1} B + D` from the steer
   angle to each output, as rational functions of :math:`s`;
5. the steady-state responses :math:`S = G(0)` (eqs. 1.21-1.24, 1.40), the
   stability factor :math:`K` and critical speed (eqs. 1.28-1.31), the tangent
   speed (where :math:`S_\beta = 0`) and the lag times
   :math:`\tau = -G'(0)/G(0)`;
6. beyond the linear law (:func:`derive_tires`), the lateral force of one
   axle for the Fiala tire, the brush model integrated over the contact
   patch, and for the Magic Formula with :math:`B` solved from
   :math:`BCD = C_\alpha`: their slopes at zero slip are the linear law's.

sympy is imported by this module only, and no numeric path imports this
module. The derivation is written out once, at development time, as the
plain-numpy module :mod:`lazyveh_ctrl.core.derived` (common subexpressions,
one function per quantity, vectorised) by::

    python -m lazyveh_ctrl.symbolic generate

That module is committed; :func:`check_generated` (run by the tests) proves
that it still matches this derivation. :func:`numeric` lambdifies the same
expressions for scripts, and is the tests' independent path.

Examples
--------
>>> from lazyveh_ctrl import symbolic
>>> model = symbolic.derive()
>>> model.steady_state["S_kappa"]  # doctest: +SKIP
>>> print(symbolic.latex("S_kappa"))  # doctest: +SKIP
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import sys
from pathlib import Path

import sympy as sp

from .core.conventions import COEFFICIENT_NAMES, OUTPUTS, PARAM_NAMES, STEADY_STATE_NAMES
from .core.reprs import short_repr

__all__ = [
    "BicycleModel",
    "GENERATED_PATH",
    "TireLaws",
    "chapter_form",
    "check_generated",
    "derive",
    "derive_tires",
    "generate",
    "latex",
    "main",
    "numeric",
    "substitute",
    "symbols",
    "to_tf",
]



@functools.cache
def symbols() -> dict[str, sp.Symbol]:
    """The sympy symbols of the model, by code name.

    Returns
    -------
    dict
        ``mass, a1, a2, yaw_inertia, cornering_stiffness_front,
        cornering_stiffness_rear`` (positive parameters), ``v_x`` (positive
        speed), ``v_y, r, delta`` (real) and ``s`` (Laplace variable); for
        one axle's tire law (:func:`derive_tires`) the slip angle ``alpha``
        (real), the load ``F_z``, the friction ``mu``, the cornering
        stiffness ``cornering_stiffness`` (positive) and the Magic Formula's
        ``pacejka_B, pacejka_C, pacejka_D`` (positive) and ``pacejka_E``
        (real); for the chapter's compact forms (:func:`chapter_form`) the
        wheelbase ``wheelbase`` :math:`l` (positive) and the stability
        factor ``stability_factor`` :math:`K` (real).
    """
    pos = {"positive": True}
    return {
        "mass": sp.Symbol("m", **pos),
        "a1": sp.Symbol("a_1", **pos),
        "a2": sp.Symbol("a_2", **pos),
        "yaw_inertia": sp.Symbol("I_z", **pos),
        "cornering_stiffness_front": sp.Symbol("C_alpha1", **pos),
        "cornering_stiffness_rear": sp.Symbol("C_alpha2", **pos),
        "v_x": sp.Symbol("v_x", **pos),
        "v_y": sp.Symbol("v_y", real=True),
        "r": sp.Symbol("r", real=True),
        "delta": sp.Symbol("delta", real=True),
        "s": sp.Symbol("s"),
        # One axle's tire (derive_tires): slip angle, load, friction, stiffness, shape.
        "alpha": sp.Symbol("alpha", real=True),
        "F_z": sp.Symbol("F_z", **pos),
        "mu": sp.Symbol("mu", **pos),
        "cornering_stiffness": sp.Symbol("C_alpha", **pos),
        "pacejka_B": sp.Symbol("B", **pos),
        "pacejka_C": sp.Symbol("C", **pos),
        "pacejka_D": sp.Symbol("D", **pos),
        "pacejka_E": sp.Symbol("E", real=True),
        # The chapter's shorthands: l = a1 + a2 and K of eq. (1.31).
        "wheelbase": sp.Symbol("l", **pos),
        "stability_factor": sp.Symbol("K", real=True),
    }




@dataclasses.dataclass(frozen=True)
class BicycleModel:
    """The derived expressions of the linear bicycle model (all sympy).

    Attributes
    ----------
    tire_forces : dict
        ``F_y1, F_y2`` from the linear tire law, eqs. (1.2)-(1.3), (1.6).
    force_system : dict
        ``F_y, M_z``, eqs. (1.4)-(1.5).
    coefficients : dict
        ``C_r, C_beta, C_delta, D_r, D_beta, D_delta``, eqs. (1.7)-(1.8).
    A, B, C, D : sympy.Matrix
        State space of eq. (1.14), states ``(v_y, r)``, input ``delta``,
        outputs :data:`OUTPUTS`.
    transfer_functions : dict
        Output name -> rational function of ``s`` (delta -> output).
    steady_state : dict
        ``S_y, S_r, S_beta, S_a, S_kappa`` = G(0), eqs. (1.21)-(1.24), (1.40).
    steady_state_derivative : dict
        Output name -> G'(0) [output unit s per rad].
    lag_times : dict
        Output name -> tau = -G'(0)/G(0) [s].
    characteristic_polynomial : sympy.Expr
        Monic characteristic polynomial of A in ``s``.
    stability_denominator : sympy.Expr
        D of eq. (1.28), the steady-state denominator up to a positive factor.
    stability_factor : sympy.Expr
        K of eq. (1.31), derived from D.
    critical_speed : sympy.Expr
        sqrt(-1/K), eq. (1.30) (real only for K < 0).
    characteristic_speed : sympy.Expr
        sqrt(1/K) (real only for K > 0).
    tangent_speed : sympy.Expr
        The speed where S_beta = 0.
    """

    tire_forces: dict
    force_system: dict
    coefficients: dict
    A: sp.Matrix
    B: sp.Matrix
    C: sp.Matrix
    D: sp.Matrix
    transfer_functions: dict
    steady_state: dict
    steady_state_derivative: dict
    lag_times: dict
    characteristic_polynomial: sp.Expr
    stability_denominator: sp.Expr
    stability_factor: sp.Expr
    critical_speed: sp.Expr
    characteristic_speed: sp.Expr
    tangent_speed: sp.Expr

    def expressions(self) -> dict[str, sp.Expr]:
        """All scalar expressions by name (for :func:`latex` and :func:`numeric`)."""
        out = {}
        out.update(self.tire_forces)
        out.update(self.force_system)
        out.update(self.coefficients)
        out.update({f"G_{k}": v for k, v in self.transfer_functions.items()})
        out.update(self.steady_state)
        out.update({f"dG_{k}": v for k, v in self.steady_state_derivative.items()})
        out.update({f"tau_{k}": v for k, v in self.lag_times.items()})
        out.update({
            "characteristic_polynomial": self.characteristic_polynomial,
            "stability_denominator": self.stability_denominator,
            "K": self.stability_factor,
            "critical_speed": self.critical_speed,
            "characteristic_speed": self.characteristic_speed,
            "tangent_speed": self.tangent_speed,
        })
        return out

    def __repr__(self) -> str:
        return short_repr(self, "transfer_functions", "steady_state", "lag_times",
                          stability_factor=str(self.stability_factor))


@functools.cache
def derive() -> BicycleModel:
    """Derive the bicycle model from the tire law up (cached).

    Returns
    -------
    BicycleModel
        All derived expressions.

    Notes
    -----
    The steps follow Sect. 1.1 of the chapter: eqs. (1.2)-(1.6) give the tire
    forces, (1.7)-(1.8) the force system, (1.12)-(1.14) the state space;
    the steady-state responses (1.21)-(1.24), (1.40) are the DC gains of the
    transfer functions; (1.28)-(1.31) follow from the denominator.
    """
    y = symbols()
    m, a1, a2, iz = y["mass"], y["a1"], y["a2"], y["yaw_inertia"]
    c1, c2 = y["cornering_stiffness_front"], y["cornering_stiffness_rear"]
    v_x, v_y, r, delta, s = y["v_x"], y["v_y"], y["r"], y["delta"], y["s"]

    # Kinematics of the axle centres (1.6), slip angles (1.2), tire law (1.3).
    v_y1, v_y2 = v_y + r * a1, v_y - r * a2
    alpha1, alpha2 = v_y1 / v_x - delta, v_y2 / v_x
    f_y1, f_y2 = -c1 * alpha1, -c2 * alpha2
    # Force system at the mass centre (1.4)-(1.5).
    f_y = sp.expand(f_y1 + f_y2)
    m_z = sp.expand(a1 * f_y1 - a2 * f_y2)
    # Coefficients (1.7)-(1.8): beta = v_y / v_x, so d/dbeta = v_x d/dv_y.
    coeff = {
        "C_r": sp.diff(f_y, r), "C_beta": sp.simplify(v_x * sp.diff(f_y, v_y)),
        "C_delta": sp.diff(f_y, delta),
        "D_r": sp.diff(m_z, r), "D_beta": sp.simplify(v_x * sp.diff(m_z, v_y)),
        "D_delta": sp.diff(m_z, delta),
    }
    # Newton-Euler (1.10)-(1.13): m (dv_y/dt + r v_x) = F_y, I_z dr/dt = M_z.
    rhs = sp.Matrix([f_y / m - r * v_x, m_z / iz])
    x, u = sp.Matrix([v_y, r]), sp.Matrix([delta])
    a_mat = sp.simplify(rhs.jacobian(x))
    b_mat = sp.simplify(rhs.jacobian(u))
    # Outputs: beta (1.19), a_y = dv_y/dt + r v_x = F_y / m (1.67, 1.70), kappa (1.38).
    outputs = sp.Matrix([v_y, r, v_y / v_x, f_y / m, r / v_x])
    c_mat, d_mat = outputs.jacobian(x), outputs.jacobian(u)

    # Transfer functions G(s) = C (sI - A)^-1 B + D.
    resolvent = (s * sp.eye(2) - a_mat).adjugate() / (s * sp.eye(2) - a_mat).det()
    g = c_mat * resolvent * b_mat + d_mat
    tfs = {name: sp.factor(sp.cancel(g[i, 0]), s) for i, name in enumerate(OUTPUTS)}
    ss = {sname: sp.factor(sp.cancel(tfs[name].subs(s, 0)))
          for name, sname in zip(OUTPUTS, STEADY_STATE_NAMES, strict=True)}
    dss = {name: sp.factor(sp.cancel(sp.diff(tfs[name], s).subs(s, 0))) for name in OUTPUTS}
    lags = {name: sp.factor(sp.cancel(-dss[name] / tfs[name].subs(s, 0))) for name in OUTPUTS}
    charpoly = sp.expand((s * sp.eye(2) - a_mat).det())

    # Stability (1.28)-(1.31): det A = 0 is where a pole crosses the origin.
    den = sp.expand(sp.numer(sp.together(a_mat.det())))
    den_poly = sp.Poly(den, v_x)
    scale = den_poly.coeff_monomial(1)  # l^2 C1 C2 (times a positive factor)
    k_expr = sp.factor(sp.cancel(den_poly.coeff_monomial(v_x**2) / scale))
    # The denominator of (1.28) is scale-normalised to l^2 C1 C2 at v_x = 0.
    l_sq_c1c2 = sp.factor((a1 + a2) ** 2 * c1 * c2)
    d_128 = sp.expand(sp.cancel(den * l_sq_c1c2 / scale))
    v_crit = sp.sqrt(-1 / k_expr)
    v_char = sp.sqrt(1 / k_expr)
    # Tangent speed: the positive root in v_x of the numerator of S_beta.
    num_beta = sp.numer(sp.together(ss["S_beta"]))
    roots = [rt for rt in sp.solve(num_beta, v_x) if rt.is_positive is not False]
    if len(roots) != 1:
        raise RuntimeError(f"tangent speed: expected one positive root, got {roots}")
    v_tan = sp.simplify(roots[0])

    return BicycleModel(
        tire_forces={"F_y1": f_y1, "F_y2": f_y2},
        force_system={"F_y": f_y, "M_z": m_z},
        coefficients=coeff,
        A=a_mat, B=b_mat, C=c_mat, D=d_mat,
        transfer_functions=tfs,
        steady_state=ss,
        steady_state_derivative=dss,
        lag_times=lags,
        characteristic_polynomial=charpoly,
        stability_denominator=d_128,
        stability_factor=k_expr,
        critical_speed=v_crit,
        characteristic_speed=v_char,
        tangent_speed=v_tan,
    )


# -- the tire laws: where the linear law ends --------------------------------------------

@dataclasses.dataclass(frozen=True)
class TireLaws:
    r"""The lateral force laws of one axle, derived (all sympy).

    Every law has the chapter's sign (eq. 1.3): a positive slip angle
    :math:`\alpha` gives a negative force, and its slope at zero slip is
    :math:`-C_\alpha`, the cornering stiffness of the linear model.

    Attributes
    ----------
    forces : dict
        ``"linear"``, ``"fiala"``, ``"pacejka"`` -> :math:`F_y` [N] in
        ``alpha`` [rad], ``F_z`` [N], ``mu`` [-], ``cornering_stiffness``
        [N/rad] and, for Pacejka, the shape factors ``pacejka_C`` and
        ``pacejka_E``.
    slopes : dict
        The same keys -> :math:`\partial F_y/\partial\alpha` [N/rad].
    cornering_stiffness : dict
        The same keys -> :math:`-\partial F_y/\partial\alpha` at
        :math:`\alpha = 0`; each equals ``cornering_stiffness``.
    brush_force : sympy.Expr
        The brush model's force magnitude for :math:`0 \le \tan\alpha \le
        \tan\alpha_{sl}`, integrated over a parabolic pressure distribution
        (in ``z`` = :math:`\tan\alpha`).
    sliding_angle : sympy.Expr
        Fiala's :math:`\alpha_{sl} = \arctan(3\mu F_z/C_\alpha)` [rad], where
        the whole contact patch slides.
    magic_formula : sympy.Expr
        Pacejka's :math:`D\sin(C\arctan(B\alpha - E(B\alpha - \arctan
        B\alpha)))` in ``pacejka_B, pacejka_C, pacejka_D, pacejka_E``.
    pacejka_stiffness_factor : sympy.Expr
        :math:`B = C_\alpha/(C D)` with :math:`D = \mu F_z`: the B that gives
        the cornering stiffness (:math:`BCD = C_\alpha`).
    """

    forces: dict
    slopes: dict
    cornering_stiffness: dict
    brush_force: sp.Expr
    sliding_angle: sp.Expr
    magic_formula: sp.Expr
    pacejka_stiffness_factor: sp.Expr

    def __repr__(self) -> str:
        return short_repr(self, "forces", "slopes", "cornering_stiffness")


def _odd_extension(poly, u, z):
    """The odd extension to all real ``z`` of a polynomial ``poly(u)`` given for u >= 0."""
    out = 0
    for (k,), c in sp.Poly(poly, u).terms():
        out += c * z**k if k % 2 else c * sp.Abs(z) * z ** (k - 1)
    return sp.expand(out)


@functools.cache
def derive_tires() -> TireLaws:
    r"""Derive the lateral tire laws of one axle (cached).

    Returns
    -------
    TireLaws
        The linear law (1.3), the Fiala brush model and the Magic Formula,
        their slopes, and their cornering stiffness at zero slip.

    Notes
    -----
    *Linear*: :math:`F_y = -C_\alpha\alpha`, eq. (1.3).

    *Fiala* (brush model): bristles of stiffness :math:`c_p` per length
    deflect by :math:`(a - x)\tan\alpha` from the leading edge :math:`x = a`
    of a contact patch of half-length :math:`a`; they stick while that stress
    is below :math:`\mu q(x)`, with the parabolic pressure :math:`q(x) =
    \tfrac{3F_z}{4a}(1 - x^2/a^2)`, and slide behind. Integrating both
    regions and writing :math:`c_p = C_\alpha/(2a^2)` (the slope at zero
    slip) gives, with :math:`z = \tan\alpha`,

    .. math::

        F_y = -C_\alpha z + \frac{C_\alpha^2}{3\mu F_z}|z|z
              - \frac{C_\alpha^3}{27\mu^2F_z^2}z^3,\quad
        |\alpha| < \alpha_{sl} = \arctan\frac{3\mu F_z}{C_\alpha},

    and :math:`F_y = -\mu F_z\,\mathrm{sign}\,\alpha` beyond, where the whole
    patch slides. The patch length :math:`a` drops out.

    *Pacejka* (Magic Formula): :math:`F_y = -D\sin(C\arctan(B\alpha -
    E(B\alpha - \arctan B\alpha)))` with :math:`D = \mu F_z` and :math:`B`
    solved from :math:`BCD = C_\alpha`.
    """
    y = symbols()
    alpha, f_z, mu, c_alpha = y["alpha"], y["F_z"], y["mu"], y["cornering_stiffness"]
    b, c, d, e = y["pacejka_B"], y["pacejka_C"], y["pacejka_D"], y["pacejka_E"]

    # Brush model: stick from the leading edge back to x_s, slide behind it.
    x = sp.Symbol("x", real=True)
    half, c_p, z = sp.symbols("a c_p z", positive=True)
    pressure = sp.Rational(3, 4) * f_z / half * (1 - x**2 / half**2)
    stick = c_p * (half - x) * z
    (x_s,) = [s for s in sp.solve(sp.Eq(stick, mu * pressure), x) if s != half]
    brush = sp.integrate(stick, (x, x_s, half)) + sp.integrate(mu * pressure, (x, -half, x_s))
    brush = sp.expand(brush.subs(c_p, c_alpha / (2 * half**2)))
    if half in brush.free_symbols:  # pragma: no cover - a derivation that went wrong
        raise RuntimeError("the brush force depends on the patch length")
    (z_sl,) = sp.solve(sp.Eq(x_s.subs(c_p, c_alpha / (2 * half**2)), half), z)
    alpha_sl = sp.atan(z_sl)
    cubic = -_odd_extension(brush, z, sp.tan(alpha))
    fiala = sp.Piecewise((cubic, sp.Abs(alpha) < alpha_sl),
                         (-mu * f_z * sp.sign(alpha), True))
    # The slope piece by piece: the sliding force is constant.
    fiala_slope = sp.Piecewise((sp.diff(cubic, alpha), sp.Abs(alpha) < alpha_sl), (0, True))

    magic = d * sp.sin(c * sp.atan(b * alpha - e * (b * alpha - sp.atan(b * alpha))))
    (b_of_c,) = sp.solve(sp.Eq(sp.diff(magic, alpha).subs(alpha, 0), c_alpha), b)
    pacejka = -magic.subs(b, b_of_c).subs(d, mu * f_z)

    linear = -c_alpha * alpha
    forces = {"linear": linear, "fiala": fiala, "pacejka": pacejka}
    slopes = {"linear": sp.diff(linear, alpha), "fiala": fiala_slope,
              "pacejka": sp.diff(pacejka, alpha)}
    stiffness = {k: sp.simplify(-v.subs(alpha, 0)) for k, v in slopes.items()}
    return TireLaws(forces=forces, slopes=slopes, cornering_stiffness=stiffness,
                    brush_force=brush, sliding_angle=alpha_sl, magic_formula=magic,
                    pacejka_stiffness_factor=b_of_c.subs(d, mu * f_z))


def _latex_names() -> dict:
    """How the chapter writes the symbols whose code names differ."""
    y = symbols()
    return {y["cornering_stiffness_front"]: r"C_{\alpha 1}",
            y["cornering_stiffness_rear"]: r"C_{\alpha 2}"}


def _collected_in_s(expr) -> str:
    """LaTeX of a polynomial in ``s``: descending powers, each coefficient factored."""
    s = symbols()["s"]
    poly = sp.Poly(sp.expand(expr), s)
    terms = []
    for (k,), coeff in sorted(poly.terms(), reverse=True):
        c = sp.latex(sp.factor(coeff), symbol_names=_latex_names())
        power = "" if k == 0 else " s" if k == 1 else f" s^{{{k}}}"
        if k == 0:
            terms.append(c)
        elif coeff == 1:
            terms.append(power.strip())
        else:
            terms.append(rf"\left({c}\right){power}")
    return " + ".join(terms).replace("+ -", "- ")


def latex(name: str) -> str:
    r"""LaTeX of a derived expression, in the chapter's symbols.

    Parameters
    ----------
    name : str
        A key of :meth:`BicycleModel.expressions`, e.g. ``"S_kappa"``,
        ``"G_r"``, ``"tau_kappa"``, ``"K"``, ``"C_r"``; or ``"A"``, ``"B"``,
        ``"C"``, ``"D"`` for the matrices.

    Returns
    -------
    str
        The LaTeX source. Cornering stiffnesses print as
        :math:`C_{\alpha 1}, C_{\alpha 2}`; a transfer function ``G_*`` prints
        as a fraction whose numerator and denominator are collected in
        powers of :math:`s`.

    Examples
    --------
    >>> print(latex("K"))  # doctest: +ELLIPSIS
    - \frac{m \left(C_{\alpha 1} a_{1} - C_{\alpha 2} a_{2}\right)}{C_{\alpha 1} ...}
    """
    model = derive()
    if name in ("A", "B", "C", "D"):
        return sp.latex(getattr(model, name), symbol_names=_latex_names())
    exprs = model.expressions()
    if name not in exprs:
        raise KeyError(f"unknown expression {name!r}; known: {', '.join(exprs)}")
    expr = exprs[name]
    if name.startswith("G_"):
        num, den = sp.fraction(sp.cancel(sp.together(expr)))
        return rf"\frac{{{_collected_in_s(num)}}}{{{_collected_in_s(den)}}}"
    return sp.latex(expr, symbol_names=_latex_names())


def substitute(expr, vehicle, v_x=None, *, exact: bool = False):
    r"""A derived expression with a vehicle's parameters (and a speed) put in.

    Parameters
    ----------
    expr : sympy.Expr or str
        An expression in the symbols of :func:`symbols`, or the name of one
        (a key of :meth:`BicycleModel.expressions`). The chapter's shorthands
        :math:`l` and :math:`K` (:func:`chapter_form`) are put in too.
    vehicle : Vehicle
        Its physical parameters replace ``m, a_1, a_2, I_z, C_alpha1,
        C_alpha2``.
    v_x : float, optional
        Forward speed [m/s] to put in too, within
        :data:`lazyveh_ctrl.plant.SPEED_RANGE`.
    exact : bool, optional
        False (default): the result as floats, a Python ``float`` when it is
        a number (a ``complex`` where it is not real, e.g. the critical speed
        of an understeering car), else an expression with float
        coefficients. True: exact sympy rationals, each float put in as the
        decimal it prints as (``1.268`` as ``317/250``), an ``int`` or a
        sympy ``Rational`` speed as itself.

    Returns
    -------
    float, complex or sympy.Expr
        What is left: a number, or an expression in ``s`` (a transfer
        function) or in the operating point ``v_y, r, delta``. Either way
        the substitution is done in exact arithmetic and, unless ``exact``,
        rounded once at the end.

    Raises
    ------
    CriticalSpeedError
        For an expression with its pole at the critical speed (the
        steady-state responses ``S_*``, their slopes ``dG_*`` and lag times
        ``tau_*``: the factor :math:`1 + K v_x^2` of eq. 1.40) and a speed at,
        above or within :data:`lazyveh_ctrl.plant.CRITICAL_MARGIN` below the
        critical speed of an oversteer car, as
        :func:`lazyveh_ctrl.steady_state_gains` (the one guard,
        :func:`lazyveh_ctrl.plant.check_below_critical`).
    OperatingPointError
        A speed that is not one number within
        :data:`lazyveh_ctrl.plant.SPEED_RANGE` (:func:`lazyveh_ctrl.plant.check_speed`).

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle
    >>> car = Vehicle.from_preset("chapter")
    >>> substitute("S_kappa", car, 25.0)  # 1/(m rad), eq. (1.66): 300/(25^2 + 750)
    0.21818181818181817
    >>> substitute("S_kappa", car, 25.0, exact=True)
    12/55
    >>> substitute("S_kappa", Vehicle.from_preset("bmw-5-series"), 25.0, exact=True)
    631750/2362119
    """
    if isinstance(expr, str):
        exprs = derive().expressions()
        if expr not in exprs:
            raise KeyError(f"unknown expression {expr!r}; known: {', '.join(exprs)}")
        expr = exprs[expr]
    y = symbols()
    values = {y[k]: _decimal(getattr(vehicle, k)) for k in PARAM_NAMES}
    values[y["wheelbase"]] = values[y["a1"]] + values[y["a2"]]
    values[y["stability_factor"]] = derive().stability_factor.xreplace(values)
    if v_x is not None:
        speed = _speed_value(v_x)
        _check_pole(sp.sympify(expr).xreplace(values), values[y["stability_factor"]],
                    vehicle, speed)
        exact_speed = isinstance(v_x, int | sp.Rational) and not isinstance(v_x, bool)
        values[y["v_x"]] = sp.Rational(v_x) if exact_speed else _decimal(speed)
    out = sp.cancel(sp.sympify(expr).xreplace(values))
    if exact:
        return out
    if out.is_number:
        value = complex(out)
        return value.real if value.imag == 0 else value
    return out.evalf()


def _check_pole(expr, k, vehicle, v_x: float) -> None:
    r"""CriticalSpeedError if ``expr`` has its pole at v_c and ``v_x`` is not below v_c.

    ``expr`` has the vehicle put in, ``k`` is its exact stability factor.
    The steady-state responses, their slopes and lag times have the factor
    :math:`1 + K v_x^2` in their denominator (eq. 1.40), zero at
    :math:`v_c = \sqrt{-1/K}` (eq. 1.30): for them the one critical-speed
    guard (:func:`lazyveh_ctrl.plant.check_below_critical`) decides, as for
    the numeric gains. A transfer function is finite there (a pole at
    :math:`s = 0`) and is not refused.
    """
    from .plant import below_critical, check_below_critical, critical_speeds

    v_c = float(critical_speeds(vehicle.params))
    if below_critical(v_x, v_c):
        return
    v = symbols()["v_x"]
    _, den = sp.fraction(sp.together(expr))
    if v not in den.free_symbols or sp.expand(den.xreplace({v: sp.sqrt(-1 / k)})) != 0:
        return
    check_below_critical(v_x, v_c, who=f"vehicle {vehicle.name or '(unnamed)'}",
                         why="(the expression has its pole at the critical speed, eq. 1.30)")


def _decimal(value: float) -> sp.Rational:
    """The exact rational of the decimal a float prints as (``1.268`` -> 317/250)."""
    return sp.Rational(repr(float(value)))


def chapter_form(name: str, *, expand: bool = False) -> sp.Expr:
    r"""A steady-state response in the chapter's compact form, with :math:`l` and :math:`K`.

    Parameters
    ----------
    name : {"S_kappa", "S_r", "S_a"}
        The curvature, yaw-rate or lateral-acceleration response.
    expand : bool, optional
        False (default): in the symbols :math:`l, K, v_x`
        (``symbols()["wheelbase"]``, ``["stability_factor"]``, ``["v_x"]``).
        True: with :math:`l = a_1 + a_2` and :math:`K` of eq. (1.31) put in,
        in the vehicle parameters, as :meth:`BicycleModel.steady_state`.

    Returns
    -------
    sympy.Expr

    Notes
    -----
    Eq. (1.40) divided through by :math:`l^2 C_{\alpha 1} C_{\alpha 2}`, whose
    denominator is then :math:`1 + K v_x^2` by eqs. (1.28)-(1.29):

    .. math::

        S_\kappa = \frac{1}{l\,(1 + K v_x^2)}, \qquad
        S_r = S_\kappa v_x, \qquad S_a = S_\kappa v_x^2

    (eqs. 1.40, 1.22, 1.24). The chapter's car gives eq. (1.66),
    :math:`S_\kappa = 300/(v_x^2 + 750)`. These are written by hand; the
    tests check that each equals the derived response.

    Examples
    --------
    >>> chapter_form("S_kappa")
    1/(l*(K*v_x**2 + 1))
    >>> from lazyveh_ctrl import Vehicle
    >>> substitute(chapter_form("S_kappa"), Vehicle.from_preset("chapter"), exact=True)
    300/(v_x**2 + 750)
    """
    y = symbols()
    v, ell, k = y["v_x"], y["wheelbase"], y["stability_factor"]
    s_kappa = 1 / (ell * (1 + k * v**2))
    forms = {"S_kappa": s_kappa, "S_r": s_kappa * v, "S_a": s_kappa * v**2}
    if name not in forms:
        raise KeyError(f"no chapter form for {name!r}; known: {', '.join(forms)}")
    if not expand:
        return forms[name]
    return forms[name].xreplace({ell: y["a1"] + y["a2"], k: derive().stability_factor})


def _speed_value(v_x) -> float:
    """A forward speed for a substitution [m/s], by the one speed check (``plant.check_speed``)."""
    from .plant import check_speed

    if isinstance(v_x, sp.Basic):  # a sympy number: its value is checked
        try:
            v_x = float(v_x)
        except TypeError:
            pass
    return check_speed(v_x, single=True)


def to_tf(name: str, vehicle, v_x):
    """A transfer function from delta as a :class:`control.TransferFunction`.

    Parameters
    ----------
    name : str
        An output (``'v_y', 'r', 'beta', 'a_y', 'kappa'``) or its transfer
        function's name (``'G_r'``).
    vehicle : Vehicle
        The car.
    v_x : float
        Forward speed [m/s].

    Returns
    -------
    control.TransferFunction
        From the derived rational function, with the exact coefficients of
        :func:`substitute` rounded once to floats; input ``delta``, output
        ``name``. It equals ``lateral_plant(vehicle, v_x)[name, "delta"]``.

    Examples
    --------
    >>> import control as ct
    >>> from lazyveh_ctrl import Vehicle
    >>> G = to_tf("r", Vehicle.from_preset("chapter"), 20.0)
    >>> round(float(ct.dcgain(G)), 4)
    5.2174
    """
    import control as ct

    output = name[2:] if name.startswith("G_") else name
    if output not in OUTPUTS:
        from .errors import OptionError

        raise OptionError(f"name must be one of {', '.join(OUTPUTS)} (or G_<output>); "
                          f"got {name!r}")
    s = symbols()["s"]
    expr = substitute(derive().transfer_functions[output], vehicle, v_x, exact=True)
    num, den = sp.fraction(sp.cancel(expr))
    num_c = sp.Poly(num, s).all_coeffs()
    den_c = sp.Poly(den, s).all_coeffs()
    lead = den_c[0]
    return ct.tf([float(c / lead) for c in num_c], [float(c / lead) for c in den_c],
                 inputs=["delta"], outputs=[output],
                 name=f"G_{output} {vehicle.name or 'vehicle'} @ v_x={float(v_x):.6g} m/s"
                 .replace(".", "p"))


def _argument_symbols():
    y = symbols()
    return [y[p] for p in PARAM_NAMES] + [y["v_x"]]


@functools.cache
def numeric(name: str):
    """Numeric function of a derived expression, made once with lambdify.

    Parameters
    ----------
    name : str
        ``"steady_state"`` (the five S_* in :data:`OUTPUTS` order),
        ``"steady_state_derivative"`` (G'(0) of each output), ``"lag_times"``,
        ``"state_space"`` (the matrices A, B, C, D), or any key of
        :meth:`BicycleModel.expressions` that does not contain ``s``.

    Returns
    -------
    callable
        ``f(mass, a1, a2, yaw_inertia, cornering_stiffness_front,
        cornering_stiffness_rear, v_x)`` on numpy arrays (broadcasting);
        vector-valued functions return a list of arrays.
    """
    model = derive()
    args = _argument_symbols()
    if name == "steady_state":
        expr = [model.steady_state[k] for k in STEADY_STATE_NAMES]
    elif name == "steady_state_derivative":
        expr = [model.steady_state_derivative[k] for k in OUTPUTS]
    elif name == "lag_times":
        expr = [model.lag_times[k] for k in OUTPUTS]
    elif name == "state_space":
        expr = [model.A, model.B, model.C, model.D]
    else:
        exprs = model.expressions()
        if name not in exprs:
            raise KeyError(f"unknown expression {name!r}")
        expr = exprs[name]
        if symbols()["s"] in expr.free_symbols:
            raise KeyError(f"{name!r} depends on s; use transfer functions via the plant")
    return sp.lambdify(args, expr, modules="numpy", cse=True)


# -- the generated numeric module ----------------------------------------------------

#: Where :func:`generate` writes the numeric model (committed with the package).
GENERATED_PATH = Path(__file__).resolve().parent / "core" / "derived.py"
_COMMAND = "python -m lazyveh_ctrl.symbolic generate"
# Optional arguments after the vehicle parameters, in this order, where used.
_OPTIONAL_ARGS = ("v_x", "v_y", "r", "delta")
_ARG_DOCS = {
    "v_x": "v_x : array_like\n        Forward speed [m/s], > 0.",
    "v_y": "v_y : array_like\n        Lateral velocity of the mass centre [m/s].",
    "r": "r : array_like\n        Yaw rate [rad/s].",
    "delta": "delta : array_like\n        Steer angle of the front wheel [rad].",
    "alpha": "alpha : array_like\n        Tire side-slip angle of the axle [rad], eq. (1.2).",
    "F_z": "F_z : array_like\n        Normal load of the axle [N], > 0.",
    "mu": "mu : array_like\n        Friction coefficient [-], > 0.",
    "cornering_stiffness": ("cornering_stiffness : array_like\n        Cornering stiffness "
                            "of the axle at the load F_z [N/rad], > 0."),
    "pacejka_C": "pacejka_C : array_like\n        Magic Formula shape factor C [-].",
    "pacejka_E": "pacejka_E : array_like\n        Magic Formula curvature factor E [-].",
}
# Arguments of the tire laws (one axle), in this order, where used.
_TIRE_ARGS = ("alpha", "F_z", "mu", "cornering_stiffness", "pacejka_C", "pacejka_E")


@dataclasses.dataclass(frozen=True)
class _Quantity:
    """One function of the generated module."""

    kind: str  # "scalar", "vector" or "matrices"
    summary: str
    returns: str
    notes: str
    exprs: tuple  # sympy expressions (scalar: one; matrices: sympy Matrices)
    tire: bool = False  # a law of one axle: arguments from _TIRE_ARGS, no vehicle


def _tire_quantities() -> dict[str, _Quantity]:
    """The tire laws of :func:`derive_tires` for the generated module, by function name."""
    laws = derive_tires()
    notes = {
        "linear": "Eq. (1.3): :math:`F_y = -C_\\alpha\\alpha`.",
        "fiala": ("The brush model (:func:`lazyveh_ctrl.symbolic.derive_tires`): a cubic in "
                  ":math:`\\tan\\alpha`\n    below :math:`\\alpha_{sl} = "
                  "\\arctan(3\\mu F_z/C_\\alpha)`, :math:`-\\mu F_z\\,"
                  "\\mathrm{sign}\\,\\alpha` beyond."),
        "pacejka": ("The Magic Formula with :math:`D = \\mu F_z` and :math:`B = "
                    "C_\\alpha/(C D)`."),
    }
    title = {"linear": "the linear tire law", "fiala": "the Fiala tire (brush model)",
             "pacejka": "the Pacejka tire (Magic Formula)"}
    out = {}
    for law in laws.forces:
        out[f"tire_force_{law}"] = _Quantity(
            "scalar", f"Lateral force of one axle, {title[law]}.",
            "ndarray\n        F_y [N]; its slope at alpha = 0 is -cornering_stiffness.",
            notes[law], (laws.forces[law],), tire=True)
        out[f"tire_slope_{law}"] = _Quantity(
            "scalar", f"Slope dF_y/dalpha of one axle, {title[law]}.",
            "ndarray\n        [N/rad]; -cornering_stiffness at alpha = 0.",
            notes[law], (laws.slopes[law],), tire=True)
    out["fiala_sliding_angle"] = _Quantity(
        "scalar", "Slip angle where the whole contact patch of a Fiala tire slides.",
        "ndarray\n        alpha_sl [rad].",
        ":math:`\\alpha_{sl} = \\arctan(3\\mu F_z/C_\\alpha)`.", (laws.sliding_angle,),
        tire=True)
    return out


def _quantities(model: BicycleModel) -> dict[str, _Quantity]:
    """The quantities written to :mod:`lazyveh_ctrl.core.derived`, by function name."""
    return dict(_vehicle_quantities(model), **_tire_quantities())


def _vehicle_quantities(model: BicycleModel) -> dict[str, _Quantity]:
    """The quantities of the bicycle model, functions of the vehicle parameters."""
    out = ", ".join(OUTPUTS)
    return {
        "tire_forces": _Quantity(
            "vector", "Lateral tire forces of the linear tire law.",
            "ndarray, shape (..., 2)\n        ``F_y1, F_y2`` [N], front and rear axle.",
            "Eqs. (1.2)-(1.3), (1.6): :math:`F_{yi} = -C_{\\alpha i}\\alpha_i`.",
            tuple(model.tire_forces[k] for k in ("F_y1", "F_y2"))),
        "force_system": _Quantity(
            "vector", "Force system at the mass centre.",
            "ndarray, shape (..., 2)\n        ``F_y`` [N], ``M_z`` [N m].",
            "Eqs. (1.4)-(1.5).",
            tuple(model.force_system[k] for k in ("F_y", "M_z"))),
        "force_coefficients": _Quantity(
            "vector", "Force-system coefficients.",
            "ndarray, shape (..., 6)\n        ``C_r, C_beta, C_delta, D_r, D_beta, D_delta`` "
            "[N s/rad, N/rad, N/rad,\n        N m s/rad, N m/rad, N m/rad].",
            "Eqs. (1.7)-(1.8).",
            tuple(model.coefficients[k] for k in COEFFICIENT_NAMES)),
        "state_space": _Quantity(
            "matrices", "State-space matrices of the lateral plant.",
            "A, B, C, D : ndarray\n        Shapes (..., 2, 2), (..., 2, 1), (..., 5, 2), "
            f"(..., 5, 1); states ``v_y, r``,\n        input ``delta``, outputs ``{out}``.",
            "Eq. (1.14), outputs eqs. (1.19), (1.70), (1.38).",
            (model.A, model.B, model.C, model.D)),
        "steady_state": _Quantity(
            "vector", "Steady-state responses G(0) of the five outputs.",
            "ndarray, shape (..., 5)\n        ``S_y`` [m/s/rad], ``S_r`` [1/s], ``S_beta`` "
            "[-], ``S_a`` [m/s^2/rad],\n        ``S_kappa`` [1/(m rad)].",
            "Eqs. (1.21)-(1.24), (1.40).",
            tuple(model.steady_state[k] for k in STEADY_STATE_NAMES)),
        "steady_state_derivative": _Quantity(
            "vector", "Slopes G'(0) of the transfer functions from delta.",
            f"ndarray, shape (..., 5)\n        In the order ``{out}`` [output unit s/rad].",
            "The derivative in s at s = 0 of :math:`G(s) = C(sI - A)^{-1}B + D`.",
            tuple(model.steady_state_derivative[k] for k in OUTPUTS)),
        "lag_times": _Quantity(
            "vector", "Lag times tau = -G'(0)/G(0).",
            f"ndarray, shape (..., 5)\n        In the order ``{out}`` [s]; infinite or nan "
            "where G(0) = 0.",
            "The first-order lag of each output under a slow steer ramp.",
            tuple(model.lag_times[k] for k in OUTPUTS)),
        "stability_denominator": _Quantity(
            "scalar", "Denominator D of the steady-state responses.",
            "ndarray\n        D [N^2/rad^2 m^2]; it vanishes at the critical speed.",
            "Eq. (1.28).", (model.stability_denominator,)),
        "stability_factor": _Quantity(
            "scalar", "Stability factor K.",
            "ndarray\n        K [s^2/m^2].", "Eq. (1.31).", (model.stability_factor,)),
        "critical_speed": _Quantity(
            "scalar", "Critical speed sqrt(-1/K) of an oversteer vehicle.",
            "ndarray\n        [m/s]; nan where K >= 0 (no critical speed).",
            "Eq. (1.30).", (model.critical_speed,)),
        "characteristic_speed": _Quantity(
            "scalar", "Characteristic speed sqrt(1/K) of an understeer vehicle.",
            "ndarray\n        [m/s]; nan where K <= 0.",
            "Sect. 1.1, with eq. (1.31).", (model.characteristic_speed,)),
        "tangent_speed": _Quantity(
            "scalar", "Tangent speed, where S_beta = 0.",
            "ndarray\n        [m/s].",
            "The positive root in v_x of the numerator of S_beta, eq. (1.23).",
            (model.tangent_speed,)),
    }


def _flat(q: _Quantity) -> list:
    if q.kind == "matrices":
        return [e for m in q.exprs for e in m]
    return list(q.exprs)


def _code_symbols() -> dict:
    """Model symbol -> plain symbol named as the code argument."""
    y = symbols()
    return {y[k]: sp.Symbol(k) for k in PARAM_NAMES + _OPTIONAL_ARGS + _TIRE_ARGS}


def _arguments(q: _Quantity) -> list[str]:
    y = symbols()
    free = set().union(*(sp.sympify(e).free_symbols for e in _flat(q)))
    if q.tire:
        return [k for k in _TIRE_ARGS if y[k] in free]
    return list(PARAM_NAMES) + [k for k in _OPTIONAL_ARGS if y[k] in free]


_HEADER = '''\
# GENERATED FILE: DO NOT EDIT. Written by `{command}`
# from the sympy derivations lazyveh_ctrl.symbolic.derive() and derive_tires()
# with sympy {version}.
# Change the derivation, then run the command again; tests/test_symbolic.py
# checks that this file matches the derivation.
r"""The bicycle model and its tire laws as plain numpy code, generated from sympy.

Each function evaluates one derived quantity of :func:`lazyveh_ctrl.symbolic.derive`
or :func:`lazyveh_ctrl.symbolic.derive_tires` with its common subexpressions
eliminated. The bicycle model's arguments are the vehicle parameters in the
order of :data:`lazyveh_ctrl.core.conventions.PARAM_NAMES` (SI units), then the
operating point where the quantity depends on it; a tire law (``tire_force_*``,
``tire_slope_*``, ``fiala_sliding_angle``) takes one axle's slip angle, load,
friction, cornering stiffness and shape factors. All broadcast against each
other as numpy arrays. Nothing here is checked: the callers validate their
inputs.

This module imports numpy only, so a numeric path never pays for sympy.
"""

import numpy

__all__ = {names!r}

#: sympy version that wrote this file.
SYMPY_VERSION = {version!r}


def _vector(*entries):
    """Entries broadcast against each other, stacked on a new last axis."""
    arrays = numpy.broadcast_arrays(*(numpy.asarray(e, dtype=float) for e in entries))
    return numpy.stack(arrays, axis=-1)


def _matrix(rows, cols, *entries):
    """Entries in row-major order as an array of shape (..., rows, cols)."""
    flat = _vector(*entries)
    return flat.reshape(flat.shape[:-1] + (rows, cols))
'''

_PARAMS_DOC = ("mass, a1, a2, yaw_inertia, cornering_stiffness_front, "
               "cornering_stiffness_rear : array_like\n"
               "        Vehicle parameters [kg, m, m, kg m^2, N/rad, N/rad].")


def _printer():
    """The NumPy printer of sympy, with a Piecewise as nested ``numpy.where``.

    ``numpy.select`` (sympy's form) costs about 15 us a call on a scalar, ten
    times ``numpy.where``; the tire laws run once per Runge-Kutta stage of a
    saturating plant.
    """
    from sympy.printing.numpy import NumPyPrinter

    class Printer(NumPyPrinter):
        def _print_Piecewise(self, expr):
            *pairs, (last, cond) = expr.args
            if cond != sp.true:
                return super()._print_Piecewise(expr)
            out = self._print(last)
            for value, test in reversed(pairs):
                out = f"numpy.where({self._print(test)}, {self._print(value)}, {out})"
            return out

    return Printer({"fully_qualified_modules": True, "allow_unknown_functions": False})


def _function_source(name: str, q: _Quantity) -> str:
    printer = _printer()
    sub = _code_symbols()
    exprs = [sp.sympify(e).xreplace(sub) for e in _flat(q)]
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_x"))
    args = _arguments(q)
    docs = [_ARG_DOCS[a] for a in args] if q.tire else (
        [_PARAMS_DOC] + [_ARG_DOCS[a] for a in args[len(PARAM_NAMES):]])
    doc_args = "\n    ".join(docs)
    lines = [f"def {name}({', '.join(args)}):",
             f'    r"""{q.summary}',
             "",
             "    Parameters",
             "    ----------",
             f"    {doc_args}",
             "",
             "    Returns",
             "    -------",
             f"    {q.returns}",
             "",
             "    Notes",
             "    -----",
             f"    {q.notes}",
             '    """']
    lines += [f"    {sym} = {printer.doprint(e)}" for sym, e in replacements]
    code = [printer.doprint(e) for e in reduced]
    if q.kind == "scalar":
        lines.append(f"    return numpy.asarray({code[0]}, dtype=float)")
    elif q.kind == "vector":
        lines.append("    return _vector(")
        lines += [f"        {c}," for c in code]
        lines.append("    )")
    else:
        parts, i = [], 0
        for m in q.exprs:
            n = m.rows * m.cols
            parts.append(f"_matrix({m.rows}, {m.cols}, " + ", ".join(code[i:i + n]) + ")")
            i += n
        lines.append("    return (")
        lines += [f"        {p}," for p in parts]
        lines.append("    )")
    return "\n".join(lines) + "\n"


@functools.cache
def generate() -> str:
    """Source text of :mod:`lazyveh_ctrl.core.derived` from the derivation now (cached).

    Returns
    -------
    str
        A plain-numpy Python module: one function per quantity of
        :func:`derive` that does not contain ``s`` (tire and force system,
        coefficients, state space, steady state, its slope, lag times, K
        and the speeds), with common subexpressions eliminated, and a
        ``SOURCE`` table of each quantity's sympy ``srepr`` so that
        :func:`check_generated` can compare it with a later derivation
        symbolically.
    """
    quantities = _quantities(derive())
    parts = [_HEADER.format(command=_COMMAND, version=sp.__version__,
                            names=sorted(quantities) + ["ARGUMENTS", "SOURCE", "SYMPY_VERSION"])]
    for name, q in quantities.items():
        parts.append("\n\n" + _function_source(name, q))
    parts.append("\n\n#: Arguments of each function, in order.\nARGUMENTS = {\n")
    parts += [f"    {name!r}: {tuple(_arguments(q))!r},\n" for name, q in quantities.items()]
    parts.append("}\n\n#: sympy ``srepr`` of each function's source expressions "
                 "(row-major for matrices).\nSOURCE = {\n")
    for name, q in quantities.items():
        parts.append(f"    {name!r}: (\n")
        parts += [f"        {sp.srepr(e)!r},\n" for e in _flat(q)]
        parts.append("    ),\n")
    parts.append("}\n")
    return "".join(parts)


def _literal(tree: ast.Module, target: str):
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == target for t in node.targets):
            return ast.literal_eval(node.value)
    raise KeyError(target)


def check_generated(text: str | None = None) -> list[str]:
    """Differences between a generated module and the derivation now.

    Parameters
    ----------
    text : str, optional
        Source of the generated module; default the committed
        :data:`GENERATED_PATH`.

    Returns
    -------
    list of str
        Empty if the module matches. With the sympy version that wrote the
        file, the text must equal :func:`generate` exactly. With another
        sympy version, which may print the same mathematics differently,
        each stored source expression (its ``srepr``) must equal the fresh
        derivation symbolically (their difference simplifies to 0), and the
        functions and their arguments must be the same.
    """
    if text is None:
        text = GENERATED_PATH.read_text(encoding="utf-8")
    fresh = generate()
    if text == fresh:
        return []
    problems = []
    tree = ast.parse(text)
    version = _literal(tree, "SYMPY_VERSION")
    if version == sp.__version__:
        problems.append(f"the text differs from what `{_COMMAND}` writes now with the same "
                        f"sympy {version}")
    stored_args, stored_src = _literal(tree, "ARGUMENTS"), _literal(tree, "SOURCE")
    quantities = _quantities(derive())
    if set(stored_src) != set(quantities):
        problems.append(f"functions differ: file has {sorted(stored_src)}, derivation "
                        f"{sorted(quantities)}")
    for name, q in quantities.items():
        if name not in stored_src:
            continue
        if tuple(stored_args.get(name, ())) != tuple(_arguments(q)):
            problems.append(f"{name}: arguments {stored_args.get(name)} != {_arguments(q)}")
        new = _flat(q)
        if len(stored_src[name]) != len(new):
            problems.append(f"{name}: {len(stored_src[name])} expressions, derivation has "
                            f"{len(new)}")
            continue
        for i, (old_text, expr) in enumerate(zip(stored_src[name], new, strict=True)):
            if not _same_as_stored(old_text, expr):
                problems.append(f"{name}[{i}] differs from the derivation: "
                                f"{sp.sympify(old_text)} != {expr}")
    return problems


@functools.lru_cache(maxsize=256)
def _same_as_stored(old_text: str, expr) -> bool:
    """:func:`_same` of a stored ``srepr`` and an expression (cached: both immutable)."""
    return _same(sp.sympify(old_text), expr)


def _same(a, b) -> bool:
    """Whether two expressions are equal identically (a quick numeric test first)."""
    y = symbols()
    # The tire point lies below Fiala's sliding angle (atan(3 mu F_z / C_alpha) = 0.18).
    point = {y[k]: sp.Rational(v) for k, v in zip(
        PARAM_NAMES + _OPTIONAL_ARGS + _TIRE_ARGS,
        ("1201", "11/10", "3/2", "1703", "61007", "58999", "97/7", "3/10", "1/7", "1/50",
         "3/100", "4001", "9/10", "60013", "13/10", "-1/2"), strict=True)}
    diff = sp.sympify(a - b)
    at = complex(diff.evalf(30, subs=point))
    scale = 1 + abs(complex(sp.sympify(a).evalf(30, subs=point)))
    if abs(at) > 1e-20 * scale:
        return False
    return sp.cancel(sp.together(diff)) == 0 or sp.simplify(diff) == 0


def main(argv=None) -> int:
    """``python -m lazyveh_ctrl.symbolic generate [--check] [--out FILE]``."""
    parser = argparse.ArgumentParser(prog="python -m lazyveh_ctrl.symbolic",
                                     description="Write the derived model as numpy code.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("generate", help=f"write {GENERATED_PATH.name} from the derivation")
    p.add_argument("--check", action="store_true",
                   help="only check that the committed file matches; exit 1 if not")
    p.add_argument("--out", type=Path, default=GENERATED_PATH, help="output file")
    args = parser.parse_args(argv)
    if args.check:
        problems = check_generated(args.out.read_text(encoding="utf-8"))
        for line in problems:
            print(line, file=sys.stderr)
        return 1 if problems else 0
    args.out.write_text(generate(), encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
