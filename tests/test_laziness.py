import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lazyveh_ctrl import (
    Maneuver,
    Vehicle,
    compare_qss,
    lag_times,
    lateral_plant,
    maneuvers,
    qss_response,
    simulate,
    steady_state_derivative,
    steady_state_gains,
)
from lazyveh_ctrl.laziness import laziness_map


@pytest.mark.parametrize("name", ["chapter", "cadillac-srx", "bmw-5-series"])
@pytest.mark.parametrize("v_x", [12.0, 20.0])
def test_ramp_offset_equals_rho_g_prime(name, v_x):
    car = Vehicle.from_preset(name)
    rho = math.radians(0.5)  # 2 deg after 4 s keeps every preset below 0.5 g
    m = maneuvers.steer_ramp(car, v_x, 0.0, rho * 4.0, 4.0, settle=1.0)
    cmp = compare_qss(car, m)
    i = int(np.argmin(np.abs(cmp.transient.time - 4.0)))
    offset = np.array([cmp[k].error[i] for k in ("v_y", "r", "beta", "a_y", "kappa")])
    expected = rho * steady_state_derivative(car, v_x)
    np.testing.assert_allclose(offset, expected, rtol=1e-6)
    # The analytic lag of the QSS comparison is -G'(0)/G(0).
    tau = lag_times(car, v_x)
    assert cmp["r"].lag_analytic == pytest.approx(tau[1], rel=1e-9)
    assert cmp["a_y"].lag_analytic == pytest.approx(tau[3], rel=1e-9)
    # The least-squares lag sees the same delay (the start transient biases it a little).
    assert cmp["r"].lag_ls == pytest.approx(tau[1], rel=0.05)


def test_qss_response_is_dc_gain_times_delta(chapter_car):
    m = maneuvers.chapter_speed_ramp(chapter_car)
    q = qss_response(chapter_car, m)
    for k in (0, 100, 250, 420, 799):
        v, d = q.inputs[0, k], q.inputs[1, k]
        dc = np.ravel(ct.dcgain(lateral_plant(chapter_car, v)))
        np.testing.assert_allclose([q.outputs[n][k] for n in ("v_y", "r", "beta", "a_y",
                                                              "kappa")], dc * d, rtol=1e-12)
        x0 = -math.sin(d * dc[2]) / (d * dc[4])  # (1.78)
        assert q.outputs["x_0"][k] == pytest.approx(x0, rel=1e-12)


def test_chapter_maneuvers_summary(chapter_car):
    cmp = compare_qss(chapter_car, maneuvers.chapter_speed_ramp(chapter_car))
    summary = cmp.summary
    assert set(summary) == {"v_y", "r", "a_y", "beta", "kappa", "x_0", "y_0"}
    # Independent path: the scipy engine minus the closed-form QSS S_a(v_x(t)) delta.
    man = maneuvers.chapter_speed_ramp(chapter_car)
    ref = simulate(chapter_car, man, engine="scipy", timepts=cmp.transient.time)
    v_x, delta = man.inputs(ref.time)
    qss_a_y = steady_state_gains(chapter_car, v_x, output="a_y") * delta
    err = ref.outputs["a_y"] - qss_a_y
    assert summary["a_y"]["max_abs_error"] == pytest.approx(np.max(np.abs(err)), rel=1e-6)
    assert summary["a_y"]["t_of_max"] == pytest.approx(ref.time[np.argmax(np.abs(err))],
                                                       abs=0.011)
    assert summary["a_y"]["unit"] == "m/s^2"
    # Transient and QSS coincide before the ramp starts (steady initial state).
    assert abs(cmp["a_y"].error[0]) < 1e-12
    cmp2 = compare_qss(chapter_car, maneuvers.chapter_steer_ramp(chapter_car))
    assert cmp2.summary["x_0"]["lag_ls"] is None  # tangent point does not move


@settings(max_examples=8)
@given(rate=st.floats(0.1, 8.0))
def test_qss_error_shrinks_with_rate(rate):
    car = Vehicle.from_preset("chapter")
    rho = math.radians(rate)
    errors = []
    for factor in (1.0, 0.5):
        m = maneuvers.steer_ramp(car, 20.0, 0.0, math.radians(1.0), 1.0 / (rate * factor),
                                 settle=0.5)
        errors.append(compare_qss(car, m)["a_y"].max_abs_error)
    assert errors[1] < errors[0]
    del rho


def test_laziness_map_claims(chapter_car):
    steer = laziness_map(chapter_car, "steer")
    assert steer.max_error.shape == (4, 4)
    claims = steer.claims
    assert claims["smaller_rate_lazier"]
    assert claims["smaller_magnitude_shorter"]
    speed = laziness_map(chapter_car, "speed")
    assert speed.claims["smaller_rate_lazier"]
    # Each entry of the batch map equals a single simulation.
    m = maneuvers.steer_ramp(chapter_car, 20.0, math.radians(1.0),
                             math.radians(1.0) + steer.magnitudes[1],
                             steer.magnitudes[1] / steer.rates[2])
    single = compare_qss(chapter_car, m, simulate(chapter_car, m, timepts=m.timepts(0.005)))
    assert steer.max_error[1, 2] == pytest.approx(single["a_y"].max_abs_error, rel=1e-6)


def test_straight_maneuver_has_no_icr_error(chapter_car):
    m = Maneuver([0.0, 2.0], [15.0, 25.0], [0.0, 0.0])
    cmp = compare_qss(chapter_car, m)
    assert cmp["a_y"].max_abs_error == 0.0
    assert math.isnan(cmp["y_0"].max_abs_error)


def test_laziness_map_on_a_saturating_tire():
    import dataclasses

    from lazyveh_ctrl import Tire

    car = Vehicle.from_preset("chapter")
    lin = laziness_map(car)
    grippy = laziness_map(dataclasses.replace(car, tire=Tire("fiala", mu=3.0)))
    half = laziness_map(dataclasses.replace(car, tire=Tire("fiala", mu=1.5)))
    worn = laziness_map(dataclasses.replace(car, tire=Tire("fiala", mu=0.9)))
    # the small-slip limit: the Fiala force falls short of the linear one by about
    # C alpha / (3 mu F_z), so the map approaches the linear one as 1/mu
    gap_3, gap_15 = grippy.max_error - lin.max_error, half.max_error - lin.max_error
    np.testing.assert_allclose(gap_3, 0.5 * gap_15, rtol=0.25)
    # mu 0.9: the QSS of the linear S-gains misses the saturating car by more, everywhere
    assert np.all(worn.max_error > lin.max_error)
    assert np.all(worn.max_error > grippy.max_error)
    # the ICR signals too run on the saturating plant (simulate dispatches): the QSS's
    # tangent point misses the worn tire's by more, everywhere
    icr = {mu: laziness_map(dataclasses.replace(car, tire=Tire("fiala", mu=mu)),
                            output="y_0").max_error for mu in (0.9, 3.0)}
    assert np.all(icr[0.9] > icr[3.0]) and np.all(icr[3.0] > laziness_map(car, output="y_0")
                                                  .max_error)


def test_comparison_is_a_mapping_with_short_reprs(chapter_car):
    m = maneuvers.chapter_steer_ramp(chapter_car)
    cmp = compare_qss(chapter_car, m)
    names = ["v_y", "r", "a_y", "beta", "kappa", "x_0", "y_0"]
    # the Mapping protocol: iteration gives the names, in their order
    assert list(cmp) == names and len(cmp) == 7 and "r" in cmp and "delta" not in cmp
    assert list(cmp.keys()) == names
    assert [c.name for c in cmp.values()] == names
    assert dict(cmp.items())["r"] is cmp["r"] and cmp.get("delta") is None
    with pytest.raises(KeyError):
        cmp["delta"]
    # a few hundred characters, naming the key numbers (not 30k of arrays)
    text = repr(cmp)
    assert len(text) <= 300
    assert text.startswith("QSSComparison(vehicle=Vehicle('chapter'), maneuver=Maneuver(")
    assert f"'r': {cmp['r'].lag_analytic:.4g}" in text
    one = repr(cmp["a_y"])
    assert len(one) <= 300 and f"max_abs_error={cmp['a_y'].max_abs_error:.4g}" in one
    assert "unit='m/s^2'" in one
    # summary is a property, as the rest of the result's attributes
    assert cmp.summary["r"] == cmp["r"].summary
    assert cmp.summary["r"]["lag_analytic"] == pytest.approx(cmp["r"].lag_analytic)


def test_laziness_map_repr_is_short(chapter_car):
    lmap = laziness_map(chapter_car, "steer", magnitudes=[0.01, 0.02], rates=[0.01, 0.02],
                        dt=0.01)
    text = repr(lmap)
    assert len(text) <= 300
    lo, hi = np.min(lmap.max_error), np.max(lmap.max_error)
    assert f"max_error=array(2x2, {lo:.4g}..{hi:.4g})" in text
    assert "kind='steer'" in text


# -- issue 18: API errors that escape the hierarchy -------------------------------------------

def test_api_errors_that_escape_the_hierarchy_compare_qss_with_a_batch_response(chapter_car):
    """Issue 18: a batch response gave an IndexError; now a LazyVehError naming response."""
    from lazyveh_ctrl.errors import LazyVehError

    m = Maneuver([0.0, 0.2], [20.0, 20.0], [0.0, 0.01])
    for response, words in ((simulate(chapter_car, [m, m]), "got a batch of 2 trace(s)"),
                            (simulate(chapter_car, [m]), "got a batch of 1 trace(s)"),
                            (np.zeros((12, 5)), "TimeResponseData of one maneuver")):
        with pytest.raises(LazyVehError) as info:
            compare_qss(chapter_car, m, response)
        assert info.value.argument == "response" and words in str(info.value), info.value
    one = compare_qss(chapter_car, m, simulate(chapter_car, m))     # one trace: compared
    assert one["r"].error.shape == one.transient.time.shape


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"magnitudes": []}, "magnitudes must be a non-empty 1-D sequence of numbers > 0 rad, "
                         "got []"),
    ({"rates": []}, "rates must be a non-empty 1-D sequence of numbers > 0 rad/s, got []"),
    ({"magnitudes": [[0.01]]}, "magnitudes must be a non-empty 1-D sequence"),
    ({"magnitudes": "ab"}, "magnitudes must be numbers in rad, got 'ab'"),
    ({"magnitudes": [0.01, "a"]}, "magnitudes must be numbers in rad, got [0.01, 'a']"),
    ({"magnitudes": [-0.01]}, "magnitudes must be finite and > 0 rad, got -0.01"),
    ({"kind": "speed", "rates": [math.nan]}, "rates must be finite and > 0 m/s^2, got nan"),
    ({"threshold": "a"}, "threshold must be a number in m/s^2, got 'a'"),
    ({"output": "r", "threshold": -1.0}, "threshold must be finite and > 0 rad/s, got -1.0"),
], ids=["magnitudes=[]", "rates=[]", "2-D", "string", "a string value", "negative", "nan",
        "threshold='a'", "threshold=-1"])
def test_api_errors_that_escape_the_hierarchy_laziness_map_magnitudes(chapter_car, kwargs,
                                                                      words):
    """Issue 18: magnitudes=[] gave a plain ValueError (min() of an empty sequence)."""
    from lazyveh_ctrl.errors import LazyVehError

    with pytest.raises(LazyVehError) as info:
        laziness_map(chapter_car, **kwargs)
    assert info.value.argument == next(k for k in kwargs if k not in ("kind", "output"))
    assert words in str(info.value), str(info.value)


@pytest.mark.parametrize(("kwargs", "argument", "words"), [
    ({"levels": ["0.2", "0.5"]}, "levels", "levels must be numbers in [-], got ['0.2', '0.5']"),
    ({"levels": [True, False]}, "levels", "levels must be numbers in [-], got [True, False]"),
    ({"levels": [0.2, 1.5]}, "levels", "each > 0 and < 1 [-]"),
    ({"thresholds": "0.1"}, "thresholds", "thresholds must be numbers in [-], got '0.1'"),
    ({"thresholds": [0.1, 0.05]}, "thresholds", "thresholds must be increasing"),
], ids=["levels strings", "levels booleans", "levels 1.5", "thresholds string",
        "thresholds decreasing"])
def test_api_errors_that_escape_the_hierarchy_laziness_limit_levels(chapter_car, kwargs,
                                                                    argument, words):
    """Strings and booleans were read as numbers by numpy ('0.2' as 0.2, True as 1)."""
    from lazyveh_ctrl.errors import LazyVehError
    from lazyveh_ctrl.laziness import laziness_limit

    with pytest.raises(LazyVehError) as info:
        laziness_limit(chapter_car, tire="fiala", mu=0.9, **kwargs)
    assert info.value.argument == argument and words in str(info.value), str(info.value)
