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
   :math:`\tau = -G'(0)/G(0)`.

sympy is imported by this module only; the package does not import this
module until it is first used, so ``import lazyveh_ctrl`` stays fast. The
numeric kernels are made once with ``lambdify(..., cse=True)`` and cached.

Examples
--------
>>> from lazyveh_ctrl import symbolic
>>> model = symbolic.derive()
>>> model.steady_state["S_kappa"]  # doctest: +SKIP
>>> print(symbolic.latex("S_kappa"))  # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import functools

import sympy as sp

__all__ = [
    "OUTPUTS",
    "BicycleModel",
    "derive",
    "latex",
    "numeric",
    "symbols",
]

#: Output signals of the lateral plant, in order.
OUTPUTS = ("v_y", "r", "beta", "a_y", "kappa")
#: Names of the steady-state responses, in the order of :data:`OUTPUTS`.
STEADY_STATE_NAMES = ("S_y", "S_r", "S_beta", "S_a", "S_kappa")


@functools.cache
def symbols() -> dict[str, sp.Symbol]:
    """The sympy symbols of the model, by code name.

    Returns
    -------
    dict
        ``mass, a1, a2, yaw_inertia, cornering_stiffness_front,
        cornering_stiffness_rear`` (positive parameters), ``v_x`` (positive
        speed), ``v_y, r, delta`` (real) and ``s`` (Laplace variable).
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
    }


_PARAMS = ("mass", "a1", "a2", "yaw_inertia",
           "cornering_stiffness_front", "cornering_stiffness_rear")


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


def latex(name: str) -> str:
    r"""LaTeX of a derived expression.

    Parameters
    ----------
    name : str
        A key of :meth:`BicycleModel.expressions`, e.g. ``"S_kappa"``,
        ``"G_r"``, ``"tau_kappa"``, ``"K"``, ``"C_r"``; or ``"A"``, ``"B"``,
        ``"C"``, ``"D"`` for the matrices.

    Returns
    -------
    str
        The LaTeX source.
    """
    model = derive()
    if name in ("A", "B", "C", "D"):
        return sp.latex(getattr(model, name))
    exprs = model.expressions()
    if name not in exprs:
        raise KeyError(f"unknown expression {name!r}; known: {', '.join(exprs)}")
    return sp.latex(exprs[name])


def _argument_symbols():
    y = symbols()
    return [y[p] for p in _PARAMS] + [y["v_x"]]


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
