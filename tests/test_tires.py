"""Tire laws: the derivation, the generated numpy, the inverse, the loads and the Tire table."""

import dataclasses
import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from lazyveh_ctrl import Vehicle, symbolic, tires
from lazyveh_ctrl.core import derived
from lazyveh_ctrl.core.model import GRAVITY
from lazyveh_ctrl.errors import OperatingPointError, OptionError, VehicleParameterError
from lazyveh_ctrl.tires import Tire

PACEJKA = dict(C_front=1.3, E_front=-0.5, C_rear=1.45, E_rear=0.3)
CHAPTER = np.array([1000.0, 1.0, 1.5, 1650.0, 6e4, 6e4])


@pytest.fixture(scope="module")
def laws():
    return symbolic.derive_tires()


# -- the derivation ---------------------------------------------------------------------

def test_every_law_has_the_linear_cornering_stiffness_at_zero_slip(laws):
    y = symbolic.symbols()
    assert tuple(laws.forces) == tires.TIRE_MODELS
    for model in tires.TIRE_MODELS:
        assert laws.cornering_stiffness[model] == y["cornering_stiffness"], model
        # and the law itself passes through zero, odd in alpha
        f = laws.forces[model]
        assert f.subs(y["alpha"], 0) == 0
    assert laws.forces["linear"] == -y["cornering_stiffness"] * y["alpha"]     # eq. (1.3)


def test_brush_model_is_the_textbook_fiala_cubic(laws):
    """Integrated brush force = mu F_z (1 - (1 - s)^3), s = tan(alpha)/tan(alpha_sl)."""
    y = symbolic.symbols()
    mu, f_z, c = y["mu"], y["F_z"], y["cornering_stiffness"]
    z = sp.Symbol("z", positive=True)
    s = z * c / (3 * mu * f_z)
    assert sp.simplify(laws.brush_force - mu * f_z * (1 - (1 - s) ** 3)) == 0
    assert sp.simplify(sp.tan(laws.sliding_angle) - 3 * mu * f_z / c) == 0
    # continuous and smooth where the whole patch slides (s = 1)
    cubic = laws.forces["fiala"].args[0][0]
    at = {y["alpha"]: laws.sliding_angle}
    assert sp.simplify(cubic.subs(at) + mu * f_z) == 0
    assert sp.simplify(laws.slopes["fiala"].args[0][0].subs(at)) == 0


def test_pacejka_b_gives_the_stiffness(laws):
    y = symbolic.symbols()
    b = laws.pacejka_stiffness_factor
    assert sp.simplify(b * y["pacejka_C"] * y["mu"] * y["F_z"] - y["cornering_stiffness"]) == 0


# -- the generated numpy against two other paths -------------------------------------------

def _points(rng, n=200):
    return {"alpha": rng.uniform(-0.6, 0.6, n), "F_z": rng.uniform(1e3, 9e3, n),
            "mu": rng.uniform(0.2, 1.4, n), "cornering_stiffness": rng.uniform(2e4, 1.5e5, n),
            "pacejka_C": rng.uniform(1.05, 1.95, n), "pacejka_E": rng.uniform(-2.0, 0.95, n)}


def test_generated_tire_functions_equal_the_lambdified_derivation(laws, rng):
    y = symbolic.symbols()
    point = _points(rng)
    exprs = {"fiala_sliding_angle": laws.sliding_angle}
    for model in tires.TIRE_MODELS:
        exprs[f"tire_force_{model}"] = laws.forces[model]
        exprs[f"tire_slope_{model}"] = laws.slopes[model]
    for name, expr in exprs.items():
        args = derived.ARGUMENTS[name]
        ref = sp.lambdify([y[a] for a in args], expr, modules="numpy")(*(point[a] for a in args))
        got = getattr(derived, name)(*(point[a] for a in args))
        np.testing.assert_allclose(got, np.broadcast_to(ref, got.shape), rtol=1e-12,
                                   atol=1e-9, err_msg=name)


def test_generated_tire_functions_equal_hand_written_laws(rng):
    """A second, hand-typed path: the normalised Fiala cubic and the Magic Formula in B."""
    p = _points(rng)
    alpha, f_z, mu, c = p["alpha"], p["F_z"], p["mu"], p["cornering_stiffness"]
    shape_c, shape_e = p["pacejka_C"], p["pacejka_E"]
    s = np.abs(np.tan(alpha)) * c / (3 * mu * f_z)
    fiala = -np.sign(alpha) * mu * f_z * np.where(s < 1, 1 - (1 - np.minimum(s, 1)) ** 3, 1.0)
    np.testing.assert_allclose(derived.tire_force_fiala(alpha, f_z, mu, c), fiala, rtol=1e-12,
                               atol=1e-9)
    b = c / (shape_c * mu * f_z)
    x = b * alpha
    magic = -mu * f_z * np.sin(shape_c * np.arctan(x - shape_e * (x - np.arctan(x))))
    np.testing.assert_allclose(derived.tire_force_pacejka(alpha, f_z, mu, c, shape_c, shape_e),
                               magic, rtol=1e-12, atol=1e-9)
    # slopes against central differences of the forces
    h = 1e-6
    for model, extra in (("fiala", ()), ("pacejka", (shape_c, shape_e))):
        f = getattr(derived, f"tire_force_{model}")
        fd = (f(alpha + h, f_z, mu, c, *extra) - f(alpha - h, f_z, mu, c, *extra)) / (2 * h)
        slope = getattr(derived, f"tire_slope_{model}")(alpha, f_z, mu, c, *extra)
        near_kink = np.abs(np.abs(alpha) - derived.fiala_sliding_angle(f_z, mu, c)) < 1e-5
        keep = ~near_kink if model == "fiala" else slice(None)
        np.testing.assert_allclose(slope[keep], fd[keep], rtol=1e-6, atol=1e-3 * c.max())


@given(alpha=st.floats(-1.5, 1.5), mu=st.floats(0.05, 2.0), f_z=st.floats(100.0, 2e4),
       c=st.floats(1e3, 3e5), shape_c=st.floats(1.01, 1.99), shape_e=st.floats(-5.0, 0.99))
def test_laws_are_odd_and_bounded_by_mu_f_z(alpha, mu, f_z, c, shape_c, shape_e):
    for model in ("fiala", "pacejka"):
        args = (f_z, mu, c, shape_c, shape_e)
        f = tires.lateral_force(model, alpha, *args)
        assert float(tires.lateral_force(model, -alpha, *args)) == pytest.approx(-float(f),
                                                                               abs=1e-9)
        assert abs(float(f)) <= mu * f_z * (1 + 1e-12)
        assert float(f) * alpha <= 0  # the chapter's sign: force against the slip


# -- peak and inverse -------------------------------------------------------------------------

@pytest.mark.parametrize("model", ["fiala", "pacejka"])
def test_peak_is_mu_f_z_at_the_peak_slip(model):
    f_z, mu, c = 5000.0, 0.8, 7e4
    shape = (1.3, -0.7) if model == "pacejka" else (None, None)
    a_pk = float(tires.peak_slip(model, f_z, mu, c, *shape))
    grid = np.linspace(0.0, 1.2, 240001)
    forces = -tires.lateral_force(model, grid, f_z, mu, c, *shape)
    assert forces.max() == pytest.approx(mu * f_z, rel=1e-9)
    assert float(tires.peak_force(model, f_z, mu)) == mu * f_z
    first = grid[np.argmax(forces)]  # the first grid point of the (Fiala: flat) maximum
    assert first == pytest.approx(a_pk, abs=1e-5)
    assert abs(float(tires.lateral_force_slope(model, a_pk, f_z, mu, c, *shape))) < 1e-6 * c
    if model == "fiala":
        assert a_pk == pytest.approx(math.atan(3 * mu * f_z / c), rel=1e-15)


@pytest.mark.parametrize("model", tires.TIRE_MODELS)
def test_slip_for_force_inverts_the_law(model, rng):
    f_z, mu, c = rng.uniform(2e3, 8e3, 50), rng.uniform(0.3, 1.2, 50), rng.uniform(3e4, 1e5, 50)
    shape_c, shape_e = rng.uniform(1.1, 1.9, 50), rng.uniform(-1.5, 0.9, 50)
    top = mu * f_z if model != "linear" else 0.3 * c
    force = top * np.concatenate([rng.uniform(0, 1, 48), [0.0, 1.0]])
    alpha = tires.slip_for_force(model, force, f_z, mu, c, shape_c, shape_e)
    back = -tires.lateral_force(model, alpha, f_z, mu, c, shape_c, shape_e)
    np.testing.assert_allclose(back, force, rtol=1e-12, atol=1e-9)
    if model != "linear":
        np.testing.assert_allclose(alpha[-1], tires.peak_slip(model, f_z, mu, c, shape_c,
                                                              shape_e)[-1], rtol=1e-12)
        assert np.isnan(tires.slip_for_force(model, 1.01 * mu[0] * f_z[0], f_z[0], mu[0], c[0],
                                             shape_c[0], shape_e[0]))
    # tiny forces: the small-slip law, without cancellation
    tiny = tires.slip_for_force(model, 1e-6, 5000.0, 0.9, 6e4, 1.3, -0.5)
    assert float(tiny) == pytest.approx(1e-6 / 6e4, rel=1e-9)


# -- axles -----------------------------------------------------------------------------------

def test_static_axle_loads_and_load_transfer():
    m, a1, a2 = CHAPTER[:3]
    ell = a1 + a2
    loads = tires.axle_loads(CHAPTER)
    np.testing.assert_allclose(loads, [m * GRAVITY * a2 / ell, m * GRAVITY * a1 / ell],
                               rtol=1e-15)
    moved = tires.axle_loads(CHAPTER, a_x=3.0, cg_height=0.55)
    assert moved.sum() == pytest.approx(m * GRAVITY, rel=1e-15)
    # pitch balance about the mass centre: a1 F_z1 - a2 F_z2 = -m a_x h
    assert a1 * moved[0] - a2 * moved[1] == pytest.approx(-m * 3.0 * 0.55, rel=1e-12)
    stiff = tires.axle_stiffness(CHAPTER, a_x=3.0, cg_height=0.55)
    np.testing.assert_allclose(stiff / CHAPTER[4:], moved / loads, rtol=1e-14)
    np.testing.assert_array_equal(tires.axle_stiffness(CHAPTER, 0.0, 0.55), CHAPTER[4:])
    # a lifted axle carries nothing
    lifted = tires.axle_forces("fiala", CHAPTER, [0.05, 0.05], mu=0.9, cg_height=0.55,
                               a_x=GRAVITY * a2 / 0.55 * 1.01)
    assert lifted[0] == 0.0 and lifted[1] < 0


def test_check_longitudinal_acceleration():
    with pytest.raises(OperatingPointError, match="cg_height"):
        tires.check_longitudinal_acceleration(CHAPTER, 1.0, None)
    tires.check_longitudinal_acceleration(CHAPTER, 0.0, None)
    with pytest.raises(OperatingPointError, match=r"a_x must be between -17\.8364 and 26\.7545"):
        tires.check_longitudinal_acceleration(CHAPTER, 30.0, 0.55)
    with pytest.raises(OperatingPointError, match="finite"):
        tires.check_longitudinal_acceleration(CHAPTER, math.nan, 0.55)


# -- the Tire table and the vehicle ---------------------------------------------------------

GOOD = dict(mass=1000.0, a1=1.0, a2=1.5, yaw_inertia=1650.0,
            cornering_stiffness_front=6e4, cornering_stiffness_rear=6e4)


@pytest.mark.parametrize(("kwargs", "pattern"), [
    (dict(model="fiala", mu=0.0), r"tire mu \[-\] must be > 0, got 0\.0"),
    (dict(model="fiala", mu=-1.0), "must be > 0"),
    (dict(model="fiala", mu=math.nan), "mu .* must be finite, got nan"),
    (dict(model="fiala", mu=math.inf), "must be finite"),
    (dict(model="fiala", mu=True), "must be a number, got True"),
    (dict(model="fiala", mu="1"), "must be a number"),
    (dict(model="fiala", mu=5.0), r"must be >= 0\.01 and <= 3, got 5\.0"),
    (dict(model="fiala"), "mu .* is required by the fiala tire law"),
    (dict(model="linear", mu=1.0), "not used by the linear tire law"),
    (dict(model="fiala", mu=1.0, cg_height=0.0), r"cg_height \[m\] must be > 0"),
    (dict(model="fiala", mu=1.0, C_front=1.3), "C_front is a Pacejka"),
    (dict(model="pacejka", mu=1.0, C_front=1.3, E_front=0.0, C_rear=1.3), "E_rear .* required"),
    (dict(model="pacejka", mu=1.0, **dict(PACEJKA, C_rear=2.5)), r"C_rear \[-\] must be > 1 "
                                                                 r"and < 2 .* got 2\.5"),
    (dict(model="pacejka", mu=1.0, **dict(PACEJKA, E_front=1.0)), "E_front .* must be >= -10 "
                                                                  "and < 1"),
    (dict(model="pacejka", mu=1.0, B_front=-3.0, **PACEJKA), r"B_front \[1/rad\] must be > 0"),
])
def test_bad_tires_name_the_field_the_unit_and_the_range(kwargs, pattern):
    with pytest.raises(VehicleParameterError, match=pattern):
        Tire(**kwargs)


def test_unknown_tire_model_is_an_option_error():
    with pytest.raises(OptionError, match="tire model must be one of 'linear', 'fiala', "
                                          "'pacejka'; got 'brush'"):
        Tire("brush", mu=1.0)


def test_vehicle_default_tire_and_unchanged_behaviour():
    car = Vehicle(*GOOD.values())
    assert car.tire == Tire() and car.tire.model == "linear" and not car.tire.load_transfer
    assert car.params.tolist() == list(GOOD.values())
    assert Vehicle(**car.to_dict()) == car
    wet = car.replace(tire=Tire("fiala", mu=0.4))
    assert wet.tire.mu == 0.4 and car.tire.model == "linear"
    assert wet.params.tolist() == car.params.tolist() and hash(wet) != hash(car)
    assert Vehicle(**wet.to_dict()) == wet
    assert car.replace(tire={"model": "fiala", "mu": 0.4}) == wet
    with pytest.raises(VehicleParameterError, match="tire must be a Tire"):
        car.replace(tire="fiala")
    with pytest.raises(VehicleParameterError, match=r"unknown tire key\(s\) \['grip'\]"):
        car.replace(tire={"model": "fiala", "grip": 1.0})


def test_pacejka_b_must_give_the_cornering_stiffness():
    loads = tires.axle_loads(list(GOOD.values()))
    exact = 6e4 / (1.3 * 0.9 * loads[0])
    car = Vehicle(**GOOD, tire=Tire("pacejka", mu=0.9, B_front=exact, **PACEJKA))
    assert car.tire.B_front == exact
    with pytest.raises(VehicleParameterError) as info:
        Vehicle(**GOOD, tire=Tire("pacejka", mu=0.9, B_front=1.001 * exact, **PACEJKA))
    message = str(info.value)
    assert "B_front" in message and f"{exact:.10g} 1/rad" in message
    assert "C_alpha1 = 60000 N/rad" in message and "leave B_front out" in message
    # the numbers the plant uses reproduce the stiffness: B C D = C_alpha
    b = tires.pacejka_stiffness_factor(6e4, loads[0], 0.9, 1.3)
    assert float(b * 1.3 * 0.9 * loads[0]) == pytest.approx(6e4, rel=1e-15)


def test_toml_tire_table(tmp_path):
    body = "[vehicle]\n" + "\n".join(f"{k} = {v!r}" for k, v in GOOD.items()) + "\n"
    path = tmp_path / "car.toml"
    path.write_text(body)
    assert Vehicle.from_toml(path).tire == Tire()
    path.write_text(body + "[tire]\nmodel = 'pacejka'\nmu = 0.95\ncg_height = 0.5\n"
                    "C_front = 1.3\nE_front = -0.5\nC_rear = 1.45\nE_rear = 0.3\n")
    car = Vehicle.from_toml(path)
    assert car.tire == Tire("pacejka", mu=0.95, cg_height=0.5, **PACEJKA)
    for table, pattern in [("model = 'fiala'\nmu = 0.0\n", r"\[tire\] tire mu \[-\] must be > 0"),
                           ("model = 'fiala'\nmu = nan\n", "must be finite"),
                           ("model = 'fiala'\nmu = 1.0\nwet = true\n", "unknown tire key"),
                           ("model = 'slick'\n", "tire model must be one of"),
                           ("model = 'pacejka'\nmu = 1.0\nC_front = 1.3\nE_front = 0.0\n"
                            "C_rear = 1.3\nE_rear = 0.0\nB_front = 5.0\n",
                            "B_front = 5.0 1/rad does not give the front cornering")]:
        path.write_text(body + "[tire]\n" + table)
        with pytest.raises(VehicleParameterError, match=pattern) as info:
            Vehicle.from_toml(path)
        assert str(path) in str(info.value)
    path.write_text(body + "[tyre]\nmodel = 'fiala'\n")
    with pytest.raises(VehicleParameterError, match=r"only \[vehicle\] and \[tire\]"):
        Vehicle.from_toml(path)


def test_tire_is_frozen_and_law_params():
    tire = Tire("pacejka", mu=1.0, **PACEJKA)
    with pytest.raises(dataclasses.FrozenInstanceError):
        tire.mu = 2.0
    assert tire.law_params() == {"mu": 1.0, "shape_c": (1.3, 1.45), "shape_e": (-0.5, 0.3),
                                 "cg_height": None}
    assert Tire("fiala", mu=0.7).law_params()["shape_c"] is None


def test_with_law_keeps_what_the_new_law_uses():
    car = Vehicle.from_preset("chapter")
    fiala = Tire("fiala", mu=0.9, cg_height=0.5)
    assert fiala.with_law(mu=0.5) == Tire("fiala", mu=0.5, cg_height=0.5)
    assert fiala.with_law("linear") == Tire(cg_height=0.5)
    magic = dict(C_front=1.3, E_front=-0.5, C_rear=1.3, E_rear=-0.5)
    pac = car.replace(tire=Tire("pacejka", mu=0.9, **magic)).tire  # B derived by the car
    stated = dataclasses.replace(pac, B_front=pac.B_front or 10.0, B_rear=pac.B_rear or 10.0)
    wet = stated.with_law(mu=0.5)
    assert wet.B_front is None and wet.B_rear is None and wet.C_front == 1.3  # B follows mu
    car.replace(tire=wet)  # a valid car: B derived again from the stiffness
    assert stated.with_law("fiala") == Tire("fiala", mu=0.9)
    with pytest.raises(VehicleParameterError, match="not used by the linear tire law"):
        fiala.with_law("linear", mu=0.9)
    with pytest.raises(VehicleParameterError, match="required by the pacejka tire law"):
        fiala.with_law("pacejka")


# -- issue 19: the folded axle law of the kernels ------------------------------------------

@pytest.mark.parametrize("model", ["linear", "fiala", "pacejka"])
def test_axle_law_is_the_generated_law_within_a_few_ulp(model):
    """tires.axle_law (constants folded per axle, numpy and Python floats) against
    lateral_force (the generated expressions of core.derived): across the sliding angle,
    beyond the Pacejka peak, on a lifted axle and for nan."""
    rng = np.random.default_rng(19)
    alpha = np.concatenate([rng.uniform(-0.5, 0.5, 400), np.linspace(-0.2, 0.2, 401)])
    f_z = np.array([5886.0, 3924.0, -10.0])  # front, rear, a lifted axle
    c_alpha = np.array([6e4, 5e4, 6e4])
    shape = None if model != "pacejka" else np.array([1.35, 1.6, 1.35])
    curv = None if model != "pacejka" else np.array([-0.5, 0.4, -0.5])
    ref = tires.lateral_force(model, alpha[:, None], f_z, 0.9, c_alpha, shape, curv)
    got = tires.axle_law(model, f_z, 0.9, c_alpha, shape, curv)(alpha[:, None])
    scale = np.max(np.abs(ref[:, :2]))
    np.testing.assert_allclose(got, ref, rtol=0, atol=4e-15 * scale)
    if model == "fiala":  # it slides beyond alpha_sl: the clip is the sliding branch
        slide = float(derived.fiala_sliding_angle(f_z[0], 0.9, c_alpha[0]))
        assert np.any(np.abs(alpha) > slide) and np.any(np.abs(alpha) < slide)
    for k in range(3):
        law = tires.axle_law(model, f_z[k], 0.9, c_alpha[k], None if shape is None
                             else shape[k], None if curv is None else curv[k], floats=True)
        one = np.array([law(float(a)) for a in alpha[::8]])
        np.testing.assert_allclose(one, ref[::8, k], rtol=0, atol=4e-15 * scale)
        assert math.isnan(law(math.nan))
    assert np.isnan(tires.axle_law(model, f_z, 0.9, c_alpha, shape, curv)(np.nan)[0])
