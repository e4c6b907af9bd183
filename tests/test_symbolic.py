"""The sympy derivation against the chapter's printed formulas (identically)."""

import math

import numpy as np
import pytest
import sympy as sp

from lazyveh_ctrl import symbolic
from lazyveh_ctrl.core.conventions import OUTPUTS


@pytest.fixture(scope="module")
def model():
    return symbolic.derive()


@pytest.fixture(scope="module")
def sym():
    return symbolic.symbols()


def _zero(expr):
    """Whether an expression is identically 0: cancel (enough for a rational function)
    first, simplify where it is not."""
    expr = sp.together(expr)
    return sp.cancel(expr) == 0 or sp.simplify(expr) == 0


def test_coefficients_eq_1_7_1_8(model, sym):
    m, a1, a2 = sym["mass"], sym["a1"], sym["a2"]
    c1, c2, v = sym["cornering_stiffness_front"], sym["cornering_stiffness_rear"], sym["v_x"]
    del m
    c = model.coefficients
    assert _zero(c["C_r"] - (-a1 / v * c1 + a2 / v * c2))
    assert _zero(c["C_beta"] + (c1 + c2))
    assert _zero(c["C_delta"] - c1)
    assert _zero(c["D_r"] - (-(a1**2) / v * c1 - a2**2 / v * c2))
    assert _zero(c["D_beta"] + (a1 * c1 - a2 * c2))
    assert _zero(c["D_delta"] - a1 * c1)


def test_state_space_eq_1_14(model, sym):
    m, iz, v = sym["mass"], sym["yaw_inertia"], sym["v_x"]
    c = model.coefficients
    a_ref = sp.Matrix([[c["C_beta"] / (m * v), c["C_r"] / m - v],
                       [c["D_beta"] / (iz * v), c["D_r"] / iz]])
    b_ref = sp.Matrix([c["C_delta"] / m, c["D_delta"] / iz])
    assert sp.simplify(model.A - a_ref) == sp.zeros(2, 2)
    assert sp.simplify(model.B - b_ref) == sp.zeros(2, 1)


def test_steady_state_eq_1_17_to_1_24_and_1_40(model, sym):
    m, v = sym["mass"], sym["v_x"]
    c = model.coefficients
    cr, cb, cd = c["C_r"], c["C_beta"], c["C_delta"]
    dr, db, dd = c["D_r"], c["D_beta"], c["D_delta"]
    den = dr * cb - cr * db + m * v * db
    s_y = (dd * (cr - m * v) - dr * cd) / den * v           # (1.21)
    s_r = (cd * db - cb * dd) / den                         # (1.22)
    ss = model.steady_state
    assert _zero(ss["S_y"] - s_y)
    assert _zero(ss["S_r"] - s_r)
    assert _zero(ss["S_beta"] - s_y / v)                    # (1.23)
    assert _zero(ss["S_a"] - s_r * v)                       # (1.24)
    assert _zero(ss["S_kappa"] - (cd * db - cb * dd) / (den * v))  # (1.40)


def test_stability_eq_1_28_to_1_31(model, sym):
    m, a1, a2 = sym["mass"], sym["a1"], sym["a2"]
    c1, c2, v = sym["cornering_stiffness_front"], sym["cornering_stiffness_rear"], sym["v_x"]
    ell = a1 + a2
    d_128 = m * (c2 * a2 - c1 * a1) * v**2 + ell**2 * c1 * c2
    assert _zero(model.stability_denominator - d_128)
    k_131 = m / ell**2 * (a2 / c1 - a1 / c2)
    assert _zero(model.stability_factor - k_131)
    assert _zero(model.critical_speed**2 - (-1 / k_131))


def test_nominal_closed_forms_eq_1_62_to_1_66(model, sym):
    """(1.62)-(1.66) for the chapter's car; (1.56) has a sign misprint (ERRATA)."""
    nominal = {sym["mass"]: 1000, sym["a1"]: 1, sym["a2"]: sp.Rational(3, 2),
               sym["yaw_inertia"]: 1650, sym["cornering_stiffness_front"]: 60000,
               sym["cornering_stiffness_rear"]: 60000}
    v = sym["v_x"]
    printed = {
        "S_y": -2 * v * (v**2 - 225) / (v**2 + 750),
        "S_r": 300 * v / (v**2 + 750),
        "S_beta": -(2 * v**2 - 450) / (v**2 + 750),
        "S_a": 300 * v**2 / (v**2 + 750),
        "S_kappa": 300 / (v**2 + 750),
    }
    for name, expr in printed.items():
        assert _zero(model.steady_state[name].subs(nominal) - expr), name
    c = {k: e.subs(nominal) for k, e in model.coefficients.items()}
    assert _zero(c["C_r"] - 30000 / v)  # ERRATA: printed -30,000/v_x
    assert c["C_beta"] == -120000 and c["C_delta"] == 60000
    assert _zero(c["D_r"] + 195000 / v)
    assert c["D_beta"] == 30000 and c["D_delta"] == 60000
    assert _zero(model.tangent_speed.subs(nominal) - 15)


def test_lag_is_minus_slope_over_gain(model, sym):
    s = sym["s"]
    for name in OUTPUTS:
        g = model.transfer_functions[name]
        tau = model.lag_times[name]
        assert _zero(tau + sp.diff(g, s).subs(s, 0) / g.subs(s, 0))


def test_transfer_functions_match_state_space_numerically(model, sym):
    import control as ct

    from lazyveh_ctrl import Vehicle, lateral_plant

    car = Vehicle.from_preset("bmw-5-series")
    sub = {sym[k]: getattr(car, k) for k in ("mass", "a1", "a2", "yaw_inertia",
                                              "cornering_stiffness_front",
                                              "cornering_stiffness_rear")}
    sub[sym["v_x"]] = 17.0
    plant = lateral_plant(car, 17.0)
    for w in (0.3, 2.0, 11.0):
        ref = np.ravel(ct.evalfr(plant, 1j * w))
        got = [complex(model.transfer_functions[n].subs(sub).subs(sym["s"], 1j * w))
               for n in OUTPUTS]
        np.testing.assert_allclose(got, ref, rtol=1e-12)


def test_latex_and_numeric():
    assert "v_{x}" in symbolic.latex("S_kappa")
    assert symbolic.latex("A").startswith("\\left[")
    with pytest.raises(KeyError):
        symbolic.latex("nope")
    f = symbolic.numeric("steady_state")
    assert f is symbolic.numeric("steady_state")  # cached, not rebuilt
    np.testing.assert_allclose(f(1000, 1, 1.5, 1650, 6e4, 6e4, 25.0)[3], 300 * 625 / 1375)


def test_import_does_not_load_sympy(fresh_python):
    code = ("import sys, lazyveh_ctrl; from lazyveh_ctrl import Vehicle; "
            "Vehicle.from_preset('chapter'); assert 'sympy' not in sys.modules")
    proc = fresh_python.run(code)
    assert proc.returncode == 0, proc.stderr


# -- the generated numeric module (core/derived.py) against the derivation --------------

def test_generated_module_matches_the_derivation():
    """The committed core/derived.py is what `generate` writes now (or equal symbolically)."""
    assert symbolic.check_generated() == []


def test_check_generated_catches_a_changed_term():
    text = symbolic.GENERATED_PATH.read_text(encoding="utf-8")
    # A scratch copy whose stored source of S_kappa has the front stiffness doubled,
    # as if the derivation had changed and the file were not regenerated.
    start = text.index("    'steady_state': (\n")
    entry_start = text.index("'", text.index("\n", start) + 1)
    entry_end = text.index("\n", entry_start)
    entries = text[entry_start:entry_end]
    assert "Symbol('C_alpha1', positive=True)" in entries
    changed = entries.replace("Symbol('C_alpha1', positive=True)",
                              "Mul(Integer(2), Symbol('C_alpha1', positive=True))", 1)
    scratch = text[:entry_start] + changed + text[entry_end:]
    problems = symbolic.check_generated(scratch)
    assert any(p.startswith("steady_state[0] differs") for p in problems), problems
    # Under another sympy version the text may differ, but the mathematics may not.
    import sympy

    foreign = scratch.replace(f"SYMPY_VERSION = {sympy.__version__!r}",
                              "SYMPY_VERSION = '0.0.0'")
    problems = symbolic.check_generated(foreign)
    assert problems and not any("same sympy" in p for p in problems)
    assert symbolic.check_generated(text.replace(
        f"SYMPY_VERSION = {sympy.__version__!r}", "SYMPY_VERSION = '0.0.0'")) == []
    # An edited body with the same sympy version is caught by the text comparison.
    edited = text.replace("return numpy.asarray(", "return 2 * numpy.asarray(", 1)
    assert any("same sympy" in p for p in symbolic.check_generated(edited))


def test_generator_command_writes_the_committed_file(tmp_path):
    out = tmp_path / "derived.py"
    assert symbolic.main(["generate", "--out", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == symbolic.generate()
    assert symbolic.main(["generate", "--check", "--out", str(out)]) == 0
    out.write_text(out.read_text(encoding="utf-8").replace("_x0 = ", "_x0 = 1 + ", 1))
    assert symbolic.main(["generate", "--check", "--out", str(out)]) == 1


def _reference(model):
    """Each generated function's expressions, taken from the derivation directly."""
    return {
        "tire_forces": list(model.tire_forces.values()),
        "force_system": list(model.force_system.values()),
        "force_coefficients": [model.coefficients[k] for k in
                               ("C_r", "C_beta", "C_delta", "D_r", "D_beta", "D_delta")],
        "state_space": [e for m in (model.A, model.B, model.C, model.D) for e in m],
        "steady_state": [model.steady_state[k] for k in
                         ("S_y", "S_r", "S_beta", "S_a", "S_kappa")],
        "steady_state_derivative": [model.steady_state_derivative[k]
                                    for k in OUTPUTS],
        "lag_times": [model.lag_times[k] for k in OUTPUTS],
        "stability_denominator": [model.stability_denominator],
        "stability_factor": [model.stability_factor],
        "critical_speed": [model.critical_speed],
        "characteristic_speed": [model.characteristic_speed],
        "tangent_speed": [model.tangent_speed],
    }


def _tire_reference():
    laws = symbolic.derive_tires()
    out = {"fiala_sliding_angle": [laws.sliding_angle]}
    for law in laws.forces:
        out[f"tire_force_{law}"] = [laws.forces[law]]
        out[f"tire_slope_{law}"] = [laws.slopes[law]]
    return out


def test_generated_functions_equal_the_lambdified_expressions(model, sym, rng):
    """core/derived.py against sympy's lambdify on seeded random vehicles and speeds."""
    from lazyveh_ctrl.core import derived

    n = 64
    base = np.array([1000.0, 1.0, 1.5, 1650.0, 6e4, 6e4])
    params = base * rng.uniform(0.5, 1.5, (n, 6))
    point = {"v_x": rng.uniform(1.0, 40.0, n), "v_y": rng.normal(0.0, 1.0, n),
             "r": rng.normal(0.0, 0.3, n), "delta": rng.normal(0.0, 0.05, n),
             "alpha": rng.uniform(-0.5, 0.5, n), "F_z": rng.uniform(1e3, 9e3, n),
             "mu": rng.uniform(0.2, 1.4, n), "cornering_stiffness": rng.uniform(2e4, 2e5, n),
             "pacejka_C": rng.uniform(1.05, 1.95, n), "pacejka_E": rng.uniform(-2.0, 0.95, n)}
    k = derived.stability_factor(*params.T)
    reference = dict(_reference(model), **_tire_reference())
    assert sorted(reference) == sorted(n for n in derived.__all__ if not n.isupper())
    for name, exprs in reference.items():
        arg_names = derived.ARGUMENTS[name]
        if arg_names[:1] == ("mass",):
            values = list(params.T) + [point[a] for a in arg_names[6:]]
        else:  # a tire law of one axle
            values = [point[a] for a in arg_names]
        keep = {"critical_speed": k < 0, "characteristic_speed": k > 0}.get(name)
        if keep is not None:
            values = [v[keep] for v in values]
        ref = sp.lambdify([sym[a] for a in arg_names], exprs, modules="numpy")(*values)
        ref = np.stack(np.broadcast_arrays(*[np.asarray(r, dtype=float) for r in ref]), -1)
        got = getattr(derived, name)(*values)
        if name == "state_space":
            got = np.concatenate([g.reshape(g.shape[:1] + (-1,)) for g in got], axis=-1)
        got = np.reshape(got, ref.shape)
        assert np.all(np.isfinite(got)), name
        np.testing.assert_allclose(got, ref, rtol=1e-11, atol=1e-300, err_msg=name)


def test_numeric_paths_do_not_import_sympy(fresh_python):
    code = (
        "import sys\n"
        "from lazyveh_ctrl import Vehicle, handling, lateral_plant, steady_state_gains, "
        "lag_times, simulate, maneuvers\n"
        "car = Vehicle.from_preset('chapter')\n"
        "steady_state_gains(car, 20.0); lag_times(car, [10.0, 20.0]); lateral_plant(car, 20.0)\n"
        "handling(car); handling(Vehicle.from_preset('oversteer-demo'))\n"
        "simulate(car, maneuvers.chapter_steer_ramp(car))\n"
        "assert 'sympy' not in sys.modules, 'a numeric path imported sympy'\n"
    )
    # python-control preloaded (the simulation needs it): it is among the modules
    # checked, so it hides no import of sympy
    proc = fresh_python.run(code, preload=("control",))
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("name", ["chapter", "bmw-5-series", "oversteer-demo"])
@pytest.mark.parametrize("output", OUTPUTS)
def test_to_tf_equals_the_lateral_plant(name, output):
    import control as ct

    from lazyveh_ctrl import Vehicle, lateral_plant

    car = Vehicle.from_preset(name)
    g = symbolic.to_tf(output, car, 17.0)
    assert g.input_labels == ["delta"] and g.output_labels == [output]
    ref = lateral_plant(car, 17.0)[output, "delta"]
    for w in (0.0, 0.3, 3.0, 30.0):
        np.testing.assert_allclose(complex(ct.evalfr(g, 1j * w)), complex(ct.evalfr(ref, 1j * w)),
                                   rtol=1e-12)
    np.testing.assert_allclose(np.sort_complex(g.poles()), np.sort_complex(ref.poles()),
                               rtol=1e-12)


def test_substitute_is_exact_when_asked():
    from lazyveh_ctrl import Vehicle

    car = Vehicle.from_preset("chapter")
    s_kappa = symbolic.substitute("S_kappa", car, 25.0, exact=True)
    assert s_kappa == sp.Rational(300, 625 + 750)                                 # (1.66)
    assert symbolic.substitute("tangent_speed", car, exact=True) == 15              # Sect. 1.3.2
    third = sp.Rational(1, 3)  # a sympy Rational speed goes in as itself
    assert symbolic.substitute("S_kappa", car, third, exact=True) == 300 / (third**2 + 750)
    s = symbolic.symbols()["s"]
    g = symbolic.substitute(symbolic.derive().transfer_functions["r"], car, exact=True)
    assert g.free_symbols == {s, symbolic.symbols()["v_x"]}
    # A float goes in as the decimal it prints as: a1 = 1.268 m is 317/250 m.
    bmw = Vehicle.from_preset("bmw-5-series")
    exact = symbolic.substitute("S_kappa", bmw, 25.0, exact=True)
    assert exact == symbolic.substitute(symbolic.chapter_form("S_kappa"), bmw, 25.0, exact=True)
    assert max(len(str(exact.p)), len(str(exact.q))) <= 8


def test_substitute_gives_floats_for_floats():
    # The new user's call returned a 33-digit rational for the bmw-5-series.
    from lazyveh_ctrl import Vehicle, steady_state_gains

    for name in ("chapter", "bmw-5-series"):
        car = Vehicle.from_preset(name)
        value = symbolic.substitute("S_kappa", car, 25.0)
        assert type(value) is float
        assert value == pytest.approx(float(steady_state_gains(car, 25.0, "kappa")), rel=1e-14)
    car = Vehicle.from_preset("chapter")
    assert symbolic.substitute("S_kappa", car, 25.0) == pytest.approx(300 / (625 + 750),
                                                                      rel=1e-15)  # (1.66)
    v_c = symbolic.substitute("critical_speed", car)  # sqrt(-1/K): none for understeer
    assert type(v_c) is complex and v_c == pytest.approx(1j * math.sqrt(750.0), rel=1e-14)
    g = symbolic.substitute("G_r", car, 20.0)
    assert g.free_symbols == {symbolic.symbols()["s"]} and g.atoms(sp.Float)
    assert not [a for a in g.atoms(sp.Rational) if not a.is_Integer]


@pytest.mark.parametrize("name", ["S_kappa", "S_r", "S_a"])
def test_chapter_form_equals_the_derived_response(model, sym, name):
    # Eq. (1.40) (and 1.22, 1.24) with the denominator 1 + K v_x^2 of (1.29).
    form = symbolic.chapter_form(name)
    assert form.free_symbols == {sym["wheelbase"], sym["stability_factor"], sym["v_x"]}
    expanded = symbolic.chapter_form(name, expand=True)
    assert sp.simplify(expanded - model.steady_state[name]) == 0
    assert form.xreplace({sym["wheelbase"]: sym["a1"] + sym["a2"],
                          sym["stability_factor"]: model.stability_factor}) == expanded
    with pytest.raises(KeyError, match="S_beta"):
        symbolic.chapter_form("S_beta")


def test_chapter_form_of_s_kappa_is_eq_1_66_for_the_chapter_car(sym):
    from lazyveh_ctrl import Vehicle

    car = Vehicle.from_preset("chapter")
    got = symbolic.substitute(symbolic.chapter_form("S_kappa"), car, exact=True)
    assert sp.simplify(got - 300 / (sym["v_x"] ** 2 + 750)) == 0                 # (1.66)


def test_latex_in_the_chapters_symbols_collected_in_s():
    text = symbolic.latex("G_r")
    assert r"C_{\alpha 1}" in text and r"C_{\alpha 2}" in text and "alpha1" not in text
    num, den = text[len(r"\frac{"):].split("}{", 1)
    # numerator: a first-order polynomial in s, the s-term first; denominator second order
    assert num.index(") s") < num.index(" + ")
    assert den.startswith(r"\left(I_{z} m v_{x}^{2}\right) s^{2} + ")
    assert r"C_{\alpha 1}" in symbolic.latex("A")


# -- issue 18: the critical speed at the edge ---------------------------------------------------

def test_the_critical_speed_at_the_edge_substitute_s_kappa_at_the_pole():
    """Issue 18: substitute("S_kappa", car, v_c) gave a rational at the pole (zoo, nan+nanj)."""
    from lazyveh_ctrl import Vehicle, steady_state_gains
    from lazyveh_ctrl.errors import CriticalSpeedError
    from lazyveh_ctrl.plant import critical_speeds

    demo = Vehicle.from_preset("oversteer-demo")
    v_c = float(critical_speeds(demo.params))                  # sqrt(750) m/s, eq. (1.30)
    for v in (v_c, np.nextafter(v_c, 0.0), np.nextafter(v_c, np.inf), 30.0):
        for name in ("S_kappa", "tau_r", "dG_a_y"):
            with pytest.raises(CriticalSpeedError, match="critical speed 27.3861 m/s"):
                symbolic.substitute(name, demo, float(v))
    # exactly at the pole in exact arithmetic: m = 1200 kg puts v_c at 25 m/s (K = -1/625)
    car = Vehicle(1200.0, 1.5, 1.0, 1650.0, 60000.0, 60000.0)
    assert symbolic.substitute("K", car, exact=True) == sp.Rational(-1, 625)
    with pytest.raises(CriticalSpeedError, match="critical speed 25 m/s"):
        symbolic.substitute("S_kappa", car, 25, exact=True)
    # below it the two paths agree; the transfer function stays finite at v_c (pole at s = 0)
    assert symbolic.substitute("S_kappa", demo, 20.0) == pytest.approx(
        float(steady_state_gains(demo, 20.0, "kappa")), rel=1e-14)
    s = symbolic.symbols()["s"]
    _, den = sp.fraction(symbolic.substitute("G_r", car, 25, exact=True))
    assert den.subs(s, 0) == 0 and sp.Poly(den, s).degree() == 2


def test_api_errors_that_escape_the_hierarchy_substitute_speed_range():
    """substitute took any finite speed > 0 (1e300 m/s gave 0.0): the one speed range now."""
    from lazyveh_ctrl import Vehicle
    from lazyveh_ctrl.errors import OperatingPointError

    car = Vehicle.from_preset("chapter")
    for v in (1e300, 0.0, -1, "a", True):
        with pytest.raises(OperatingPointError, match="v_x must be") as info:
            symbolic.substitute("S_kappa", car, v)
        assert info.value.argument == "v_x"
    assert symbolic.substitute("S_kappa", car, sp.Rational(25), exact=True) == sp.Rational(12, 55)
    assert symbolic.substitute("S_kappa", car, 1000) == pytest.approx(300 / (1000**2 + 750))
