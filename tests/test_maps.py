"""Steady-state surface maps, ICR map, tangent point and inverse ICR (Sect. 1.3)."""

from __future__ import annotations

import math
from pathlib import Path

import control as ct
import matplotlib
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import optimize

from lazyveh_ctrl import Vehicle, maps
from lazyveh_ctrl.core import kinematics
from lazyveh_ctrl.core.conventions import OUTPUTS
from lazyveh_ctrl.errors import CriticalSpeedError, InfeasibleICRError, OperatingPointError
from lazyveh_ctrl.plant import handling, lateral_plant, steady_state_gains

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DET = settings(derandomize=True, deadline=None, max_examples=40)
CHAPTER = Vehicle.from_preset("chapter")
OVERSTEER = Vehicle.from_preset("oversteer-demo")
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _random_vehicle(seed: int = 20240601) -> Vehicle:
    """A random understeer car, drawn from a seeded generator."""
    rng = np.random.default_rng(seed)
    while True:
        car = Vehicle(mass=rng.uniform(800, 2500), a1=rng.uniform(0.9, 1.6),
                      a2=rng.uniform(0.9, 1.8), yaw_inertia=rng.uniform(1000, 4000),
                      cornering_stiffness_front=rng.uniform(4e4, 1.5e5),
                      cornering_stiffness_rear=rng.uniform(4e4, 1.5e5), name="random")
        if car.stability_factor > 0:
            return car


RANDOM = _random_vehicle()
VEHICLES = pytest.mark.parametrize("car", [CHAPTER, RANDOM], ids=["chapter", "random"])
SPEEDS = np.linspace(5.0, 30.0, 6)
STEERS = np.radians(np.linspace(-3.0, 3.0, 7))


def _chapter_gains(v):
    """Eqs. (1.62)-(1.66), in OUTPUTS order."""
    d = v**2 + 750
    return np.stack([-2 * v * (v**2 - 225) / d, 300 * v / d, -(2 * v**2 - 450) / d,
                     300 * v**2 / d, 300 / d], axis=-1)


# -- surface maps --------------------------------------------------------------
@VEHICLES
def test_surfaces_equal_dcgain_times_delta(car):
    m = maps.steady_state_map(car, SPEEDS, STEERS)
    assert m.V.shape == m.DELTA.shape == (SPEEDS.size, STEERS.size)
    for i, v in enumerate(SPEEDS):
        dc = np.ravel(ct.dcgain(lateral_plant(car, v)))
        for k, name in enumerate(OUTPUTS):
            np.testing.assert_allclose(m.surface(name)[i], dc[k] * STEERS, rtol=1e-10,
                                       atol=1e-14)


def test_chapter_surfaces_equal_closed_form():
    m = maps.steady_state_map(CHAPTER, SPEEDS, STEERS)
    ref = _chapter_gains(m.V) * m.DELTA[..., None]
    for k, name in enumerate(OUTPUTS):
        np.testing.assert_allclose(getattr(m, name), ref[..., k], rtol=1e-12, atol=1e-15)


def test_grid_conventions():
    m = maps.steady_state_map(CHAPTER, SPEEDS, STEERS[:3])
    np.testing.assert_array_equal(m.V[:, 0], SPEEDS)
    np.testing.assert_array_equal(m.DELTA[0], STEERS[:3])
    V, D = np.meshgrid(SPEEDS, STEERS, indexing="ij")
    same = maps.steady_state_map(CHAPTER, V, D)
    np.testing.assert_array_equal(same.a_y, maps.steady_state_map(CHAPTER, SPEEDS, STEERS).a_y)
    assert maps.steady_state_map(CHAPTER, 20.0, STEERS).r.shape == STEERS.shape
    with pytest.raises(ValueError, match="output must be one of"):
        m.surface("psi")


@DET
@given(v=st.floats(1.0, 40.0), delta=st.floats(-0.1, 0.1), scale=st.floats(-5.0, 5.0))
def test_surfaces_linear_and_odd_in_delta(v, delta, scale):
    base = maps.steady_state_map(CHAPTER, v, delta)
    scaled = maps.steady_state_map(CHAPTER, v, scale * delta)
    mirror = maps.steady_state_map(CHAPTER, v, -delta)
    for name in OUTPUTS:
        np.testing.assert_allclose(scaled.surface(name), scale * base.surface(name),
                                   rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(mirror.surface(name), -base.surface(name))


def test_straight_driving_gives_zero_surfaces():
    m = maps.steady_state_map(RANDOM, SPEEDS, [0.0])
    for name in OUTPUTS:
        np.testing.assert_array_equal(m.surface(name), 0.0)


@pytest.mark.parametrize(("v_x", "delta", "error", "match"), [
    (0.0, 0.01, OperatingPointError, "v_x must be finite, between 0.001 and 1000 m/s"),
    (10.0, np.nan, OperatingPointError, "delta must be finite"),
    (10.0, "left", OperatingPointError, "delta must be numbers in rad"),
    ([[10.0, 20.0]], [[0.01, 0.02, 0.03]], OperatingPointError, "broadcastable"),
])
def test_map_bad_inputs(v_x, delta, error, match):
    with pytest.raises(error, match=match):
        maps.steady_state_map(CHAPTER, v_x, delta)


def test_map_above_critical_speed_raises():
    with pytest.raises(CriticalSpeedError):
        maps.steady_state_map(OVERSTEER, [10.0, 30.0], [0.01])
    with pytest.raises(CriticalSpeedError):
        maps.icr_map(OVERSTEER, 30.0, 0.01)


# -- ICR map -------------------------------------------------------------------
@VEHICLES
def test_icr_map_matches_state_space_steady_state(car):
    deltas = STEERS[STEERS != 0]
    m = maps.icr_map(car, SPEEDS, deltas)
    for i, v in enumerate(SPEEDS):
        G = lateral_plant(car, v)
        v_y, r = -np.linalg.solve(G.A, G.B)[:, 0, None] * deltas
        beta, kappa = v_y / v, r / v  # eqs. (1.19), (1.38)
        np.testing.assert_allclose(m.x_0[i], -np.sin(beta) / kappa, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(m.y_0[i], np.cos(beta) / kappa, rtol=1e-10)
        np.testing.assert_allclose(m.beta[i], beta, rtol=1e-10, atol=1e-15)
        np.testing.assert_allclose(m.kappa[i], kappa, rtol=1e-10)


@DET
@given(v=st.floats(1.0, 40.0), delta=st.floats(1e-4, 0.1))
def test_icr_map_mirror_symmetry(v, delta):
    left, right = maps.icr_map(RANDOM, v, delta), maps.icr_map(RANDOM, v, -delta)
    assert left.y_0 > 0 > right.y_0
    np.testing.assert_array_equal(right.x_0, left.x_0)
    np.testing.assert_array_equal(right.y_0, -left.y_0)


def test_icr_map_rejects_zero_steer():
    with pytest.raises(OperatingPointError, match="delta must be nonzero.*infinity"):
        maps.icr_map(CHAPTER, SPEEDS, [0.0, 0.01])


def test_icr_radius_is_path_radius():
    m = maps.icr_map(CHAPTER, SPEEDS, STEERS[STEERS > 0])
    np.testing.assert_allclose(np.hypot(m.x_0, m.y_0), 1 / m.kappa, rtol=1e-12)


# -- kinematics kernels ------------------------------------------------------
@DET
@given(beta=st.floats(-1.5, 1.5), kappa=st.floats(1e-4, 1.0), sign=st.sampled_from([-1, 1]))
def test_body_icr_inverts(beta, kappa, sign):
    x_0, y_0 = kinematics.body_icr(beta, sign * kappa)
    beta_back, kappa_back = kinematics.sideslip_curvature(x_0, y_0)
    assert beta_back == pytest.approx(beta, abs=1e-12)
    assert kappa_back == pytest.approx(sign * kappa, rel=1e-12)


def test_global_icr_rotates_and_translates():
    x_0, y_0 = kinematics.body_icr(0.05, 0.01)
    X0, Y0 = kinematics.global_icr(x_0, y_0, 0.0, 3.0, -2.0)
    assert (X0, Y0) == pytest.approx((x_0 + 3.0, y_0 - 2.0), rel=1e-15)
    X0, Y0 = kinematics.global_icr(x_0, y_0, math.pi / 2, 0.0, 0.0)
    assert (X0, Y0) == pytest.approx((-y_0, x_0), rel=1e-12)
    # Eqs. (1.48)-(1.49) with R = 100 m, beta = 0.05, psi = 0.3:
    R, beta, psi = 100.0, 0.05, 0.3
    X0, Y0 = kinematics.global_icr(*kinematics.body_icr(beta, 1 / R), psi, 1.0, 2.0)
    assert X0 == pytest.approx(-R * math.sin(beta) * math.cos(psi)
                               - R * math.cos(beta) * math.sin(psi) + 1.0, rel=1e-13)
    assert Y0 == pytest.approx(-R * math.sin(beta) * math.sin(psi)
                               + R * math.cos(beta) * math.cos(psi) + 2.0, rel=1e-13)


def test_steady_state_icr_finite_x0_at_zero_steer():
    x_0, y_0 = kinematics.steady_state_icr(0.0, 0.5, 0.1)
    assert x_0 == -5.0 and np.isinf(y_0)


@VEHICLES
def test_sideslip_curvature_ratio_equals_gain_ratio(car):
    v = np.linspace(0.5, 50.0, 40)
    S = steady_state_gains(car, v)
    ratio = kinematics.sideslip_curvature_ratio(car.params, v)
    np.testing.assert_allclose(ratio, S[:, 2] / S[:, 4], rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(kinematics.speed_squared_from_ratio(car.params, ratio), v**2,
                               rtol=1e-11)


def test_chapter_ratio_closed_form():
    v = SPEEDS
    np.testing.assert_allclose(kinematics.sideslip_curvature_ratio(CHAPTER.params, v),
                               -(2 * v**2 - 450) / 300, rtol=1e-13)


# -- tangent point -----------------------------------------------------------
@VEHICLES
def test_tangent_point_rear_axle_to_cg(car):
    h = handling(car)
    curve = maps.tangent_point_curve(car, [1e-3, h.tangent_speed])  # the lowest speed
    assert curve.x_0[0] == pytest.approx(-car.a2, abs=1e-7)  # kinematic turning
    assert curve.x_0[1] == pytest.approx(0.0, abs=1e-12)
    assert curve.rear_axle == -car.a2 and curve.front_axle == car.a1
    v = np.linspace(0.1, 40.0, 200)
    x_0 = maps.tangent_point_curve(car, v).x_0
    assert np.all(np.diff(x_0) > 0) and np.all(x_0 > -car.a2)


def test_chapter_tangent_speed():
    # Sect. 1.3.4: side-slip is zero at v_x = 15 m/s.
    assert maps.tangent_point_curve(CHAPTER, [15.0]).tangent_speed == pytest.approx(15.0)


def test_icr_map_x0_tends_to_tangent_point():
    m = maps.icr_map(CHAPTER, SPEEDS, [1e-7])
    np.testing.assert_allclose(m.x_0[:, 0], maps.tangent_point_curve(CHAPTER, SPEEDS).x_0,
                               rtol=1e-10, atol=1e-12)


# -- inverse ICR -------------------------------------------------------------
def _draws(seed, n=50):
    rng = np.random.default_rng(seed)
    v = rng.uniform(5.0, 30.0, n)
    delta = np.radians(rng.uniform(0.2, 3.0, n)) * rng.choice([-1.0, 1.0], n)
    return v, delta


@VEHICLES
def test_inverse_round_trip(car):
    v, delta = _draws(7)
    for k in range(v.size):
        m = maps.icr_map(car, v[k], delta[k])
        sol = maps.inverse_icr(car, m.x_0, m.y_0, a_y_max=None)
        assert isinstance(sol.v_x, float)
        assert sol.v_x == pytest.approx(v[k], rel=1e-10, abs=0)
        assert sol.delta == pytest.approx(delta[k], rel=1e-10, abs=0)
        assert sol.a_y == pytest.approx(v[k] * steady_state_gains(car, v[k], "r") * delta[k],
                                        rel=1e-10)
        assert math.copysign(1.0, sol.delta) == math.copysign(1.0, m.y_0)


@VEHICLES
def test_inverse_vectorised(car):
    v, delta = _draws(11)
    m = maps.icr_map(car, v.reshape(5, 10), delta.reshape(5, 10))
    sol = maps.inverse_icr(car, m.x_0, m.y_0, a_y_max=None)
    assert sol.v_x.shape == (5, 10)
    np.testing.assert_allclose(sol.v_x, m.V, rtol=1e-10)
    np.testing.assert_allclose(sol.delta, m.DELTA, rtol=1e-10)
    np.testing.assert_allclose(sol.beta, m.beta, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(sol.kappa, m.kappa, rtol=1e-10)


def test_inverse_chapter_closed_form():
    # v^2 = 225 - 150 beta/kappa for the chapter's car.
    beta, kappa = -0.01, 1 / 200
    x_0, y_0 = kinematics.body_icr(beta, kappa)
    sol = maps.inverse_icr(CHAPTER, x_0, y_0)
    assert sol.v_x == pytest.approx(math.sqrt(225 - 150 * beta / kappa), rel=1e-13)
    assert sol.delta == pytest.approx(kappa * (sol.v_x**2 + 750) / 300, rel=1e-13)


@VEHICLES
def test_inverse_agrees_with_root_finding_on_forward_map(car):
    rng = np.random.default_rng(3)
    for _ in range(5):
        v, delta = rng.uniform(6.0, 28.0), np.radians(rng.uniform(0.3, 2.5))
        target = maps.icr_map(car, v, delta)
        goal = np.array([float(target.x_0), float(target.y_0)])

        def residual(p, goal=goal):
            f = maps.icr_map(car, p[0], p[1] * 1e-2)
            return [float(f.x_0) - goal[0], (float(f.y_0) - goal[1]) / goal[1]]

        found = optimize.root(residual, [v * 1.1, delta * 100 * 1.2],
                              method="hybr", tol=1e-13)
        assert np.max(np.abs(found.fun)) < 1e-11
        sol = maps.inverse_icr(car, *goal, a_y_max=None)
        assert sol.v_x == pytest.approx(found.x[0], rel=1e-8)
        assert sol.delta == pytest.approx(found.x[1] * 1e-2, rel=1e-8)


@pytest.mark.parametrize(("case", "kwargs", "match"), [
    ("y0_zero", {}, "y_0 = 0"),
    ("nan", {}, "must be finite"),
    ("behind_rear_axle", {}, "no real forward speed"),
    ("too_fast", {}, "outside v_x_range"),
    ("too_slow", {"v_x_range": (10.0, 60.0)}, "outside v_x_range"),
    ("a_y", {}, "a_y_max"),
    ("delta", {"delta_max": math.radians(1.0)}, "delta_max"),
])
def test_inverse_infeasible_raises(case, kwargs, match):
    points = {
        "y0_zero": (1.0, 0.0),
        "nan": (np.nan, 100.0),
        "behind_rear_axle": (-2.0, 100.0),
        "too_fast": tuple(float(a) for a in kinematics.steady_state_icr(
            1e-3, *steady_state_gains(CHAPTER, 80.0)[[2, 4]])),
        "too_slow": tuple(float(a) for a in kinematics.steady_state_icr(
            1e-2, *steady_state_gains(CHAPTER, 5.0)[[2, 4]])),
        "a_y": tuple(float(a) for a in kinematics.steady_state_icr(
            math.radians(3.0), *steady_state_gains(CHAPTER, 30.0)[[2, 4]])),
        "delta": tuple(float(a) for a in kinematics.steady_state_icr(
            math.radians(2.0), *steady_state_gains(CHAPTER, 10.0)[[2, 4]])),
    }
    with pytest.raises(InfeasibleICRError, match=match) as info:
        maps.inverse_icr(CHAPTER, *points[case], **kwargs)
    assert isinstance(info.value, ValueError)
    assert "x_0 =" in str(info.value)


def test_inverse_above_critical_speed_raises():
    v, kappa = 35.0, 1e-3
    beta = float(kinematics.sideslip_curvature_ratio(OVERSTEER.params, v)) * kappa
    with pytest.raises(InfeasibleICRError, match="critical speed 27.38"):
        maps.inverse_icr(OVERSTEER, *kinematics.body_icr(beta, kappa))


def test_inverse_vectorised_error_names_index():
    x_0 = np.array([0.0, -2.0])
    with pytest.raises(InfeasibleICRError, match=r"index \(1,\)"):
        maps.inverse_icr(CHAPTER, x_0, 100.0)


@pytest.mark.parametrize("kwargs", [{"v_x_range": (0.0, 10.0)}, {"v_x_range": (20.0, 10.0)},
                                    {"a_y_max": 0.0}, {"delta_max": -1.0}])
def test_inverse_bad_limits(kwargs):
    with pytest.raises(OperatingPointError):
        maps.inverse_icr(CHAPTER, 0.0, 100.0, **kwargs)


# -- plots -------------------------------------------------------------------
from lazyveh_ctrl.plotting import maps as pmaps  # noqa: E402


def test_plot_surface_map_with_trajectories():
    m = maps.steady_state_map(CHAPTER, SPEEDS, STEERS)
    t = np.linspace(0, 1, 20)
    traj = [{"v_x": 10 + 10 * t, "delta": 0.036 + 0 * t, "value": 3 * t, "label": "ramp",
             "color": "blue"}, (20 + 0 * t, 0.047 * t, 5 * t)]
    p = pmaps.plot_surface_map(m, "a_y", trajectories=traj)
    assert len(p.artists["trajectories"]) == 2 and len(p.artists["surface"]) == 1
    assert p.artists["trajectories"][0].get_color() == "blue"
    assert "deg" in p.ax.get_ylabel() and "m/s^2" in p.ax.get_zlabel()
    x, y, _ = p.artists["trajectories"][1].get_data_3d()
    np.testing.assert_allclose(y, np.degrees(0.047 * t))
    with pytest.raises(TypeError, match="3-D"):
        pmaps.plot_surface_map(m, "r", ax=plt.figure().add_subplot())
    plt.close("all")


def test_plot_icr_map_lines_and_paths():
    deltas = np.radians([-2.0, -1.0, 1.0, 2.0, 3.0])
    m = maps.icr_map(CHAPTER, SPEEDS, deltas)
    fig, ax = plt.subplots()
    p = pmaps.plot_icr_map(m, ax=ax, paths=[(m.x_0[:, 2], m.y_0[:, 2], "transient", "red")])
    assert p.figure is fig
    assert len(p.artists["constant_speed"]) == 2 * SPEEDS.size  # split at delta = 0
    assert len(p.artists["constant_steer"]) == deltas.size
    assert all(line.get_color() == "black" for line in p.artists["constant_speed"])
    assert all(line.get_color() == "green" for line in p.artists["constant_steer"])
    np.testing.assert_array_equal(p.artists["paths"][0].get_xdata(), m.y_0[:, 2])
    plt.close("all")


def test_plot_tangent_point_marks():
    p = pmaps.plot_tangent_point(CHAPTER, np.linspace(0.5, 30.0, 30))
    assert p.artists["rear_axle"][0].get_ydata()[0] == -CHAPTER.a2
    assert p.artists["tangent_speed"][0].get_xdata()[0] == pytest.approx(15.0)
    plt.close("all")


# -- issue 18: API errors that escape the hierarchy; the critical speed at the edge ----------

@pytest.mark.parametrize(("kwargs", "words"), [
    ({"v_x_range": "ab"}, ["v_x_range must be a pair (low, high) of speeds in m/s", "'ab'"]),
    ({"v_x_range": ("a", "b")}, ["v_x_range must be a number", "m/s", "('a', 'b')"]),
    ({"v_x_range": (1.0, math.inf)}, ["v_x_range must be finite, between 0.001 and 1000 m/s",
                                      "inf"]),
    ({"v_x_range": (5.0, 1.0)}, ["v_x_range must be (low, high) m/s with low < high",
                                 "(5.0, 1.0)"]),
    ({"a_y_max": "5"}, ["a_y_max must be a number in m/s^2, got '5'"]),
    ({"a_y_max": math.inf}, ["a_y_max must be finite and > 0 m/s^2, got inf"]),
    ({"delta_max": math.nan}, ["delta_max must be finite and > 0 rad, got nan"]),
], ids=["v_x_range='ab'", "v_x_range=strings", "v_x_range=inf", "v_x_range=reversed",
        "a_y_max='5'", "a_y_max=inf", "delta_max=nan"])
def test_api_errors_that_escape_the_hierarchy_inverse_icr(kwargs, words):
    """Issue 18: ValueError ("ab"), TypeError ("5") and inf accepted silently, before."""
    from lazyveh_ctrl.errors import LazyVehError

    with pytest.raises(LazyVehError) as info:
        maps.inverse_icr(CHAPTER, 1.0, 50.0, **kwargs)
    assert info.value.argument == next(iter(kwargs))
    for word in words:
        assert word in str(info.value), str(info.value)


def test_inverse_icr_at_the_critical_speed_says_the_speed_is_at_the_critical_speed():
    """Issue 18: an ICR of the critical speed that also fails a_y_max gave the a_y message only."""
    v_c = handling(OVERSTEER).critical_speed
    # the ICR printed to 6 digits (as the messages print it): v_x = v_c (1 - 2.6e-7),
    # outside CRITICAL_MARGIN, so the first limit it fails is a_y_max
    with pytest.raises(InfeasibleICRError) as info:
        maps.inverse_icr(OVERSTEER, 6.49542, 99.7888)
    message = str(info.value)
    assert "|a_y| above a_y_max" in message
    assert f"at the critical speed {v_c:.6g} m/s, below it by a relative 2.6e-07" in message
    # the ICR of v_c itself, a_y = v_c^2 kappa = 7.5 m/s^2 > 0.5 g: the critical speed
    kappa = 0.01
    beta = float(kinematics.sideslip_curvature_ratio(OVERSTEER.params, v_c)) * kappa
    with pytest.raises(InfeasibleICRError, match="speed at or above the critical speed 27.3861"):
        maps.inverse_icr(OVERSTEER, *kinematics.body_icr(beta, kappa))
    # far from v_c the a_y message stays alone
    with pytest.raises(InfeasibleICRError) as info:
        maps.inverse_icr(OVERSTEER, 1.0, 20.0)
    assert "critical" not in str(info.value)


@pytest.mark.parametrize(("call", "argument", "words"), [
    (lambda: maps.inverse_icr(CHAPTER, "a", 50.0), "x_0", "x_0 must be numbers in m, got 'a'"),
    (lambda: maps.inverse_icr(CHAPTER, [1.0, 2.0], [50.0, 60.0, 70.0]), "x_0",
     "x_0 of shape (2,) and y_0 of shape (3,) [m] must broadcast"),
    (lambda: maps.tangent_point_curve(CHAPTER, [10.0], "a"), "delta",
     "delta must be numbers in rad, got 'a'"),
    (lambda: maps.icr_map(CHAPTER, 10.0, True), "delta", "delta must be numbers in rad"),
], ids=["inverse_icr x_0='a'", "inverse_icr shapes", "tangent_point_curve delta='a'",
        "icr_map delta=True"])
def test_api_errors_that_escape_the_hierarchy_maps_arrays(call, argument, words):
    """The same probe on the maps' other arrays: plain ValueError before (or True as 1 rad)."""
    from lazyveh_ctrl.errors import LazyVehError

    with pytest.raises(LazyVehError) as info:
        call()
    assert info.value.argument == argument and words in str(info.value), str(info.value)
