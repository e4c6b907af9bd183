"""check_feasibility: findings as data, one check per limit, each limit at (1 +- 1e-6), tires."""

import dataclasses
import json
import math

import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, roads
from lazyveh_ctrl.errors import (
    CurvatureDiscontinuityWarning,
    InfeasibleRoadError,
    NearCriticalSpeedWarning,
)
from lazyveh_ctrl.feasibility import (
    ICR_V_X_RANGE,
    QUANTITIES,
    Finding,
    a_y_limit,
    check_feasibility,
)
from lazyveh_ctrl.follow import follow_road
from lazyveh_ctrl.nonlinear import handling_diagram
from lazyveh_ctrl.plant import CRITICAL_MARGIN, critical_speeds
from lazyveh_ctrl.roads import Arc, Clothoid, Line, Road
from lazyveh_ctrl.tires import Tire

V2 = 22.0  # the chapter's speed on road 2 [m/s]
G = 9.81   # the chapter's g [m/s^2] (0.5 g = 4.905 m/s^2)
#: Just inside (feasible) and just outside (infeasible) a limit: value = factor * limit.
INSIDE, OUTSIDE = 1 - 1e-6, 1 + 1e-6


@pytest.fixture(scope="module")
def car():
    return Vehicle.from_preset("chapter")


@pytest.fixture(scope="module")
def fiala(car):
    return car.replace(tire=Tire("fiala", mu=0.9))


@pytest.fixture(scope="module")
def road2():
    return roads.chapter_road_2()


@pytest.fixture(scope="module")
def gentle():
    """A road curved so little that 60 m/s is within every limit but the ICR map's speeds."""
    return Road([Line(100.0), Clothoid(100.0, 0.0, 1e-4), Arc(50.0, 1e-4)], name="gentle")


@pytest.fixture(scope="module")
def tight():
    """An arc of 50 m radius: 18 m/s needs 6.48 m/s^2, beyond 0.5 g, within mu g for mu 0.9."""
    return Road([Line(20.0), Clothoid(40.0, 0.0, 0.02), Arc(40.0, 0.02),
                 Clothoid(40.0, 0.02, 0.0), Line(20.0)], name="tight")


def _static_steer(car, kappa, v_x):
    """Eq. (1.40): delta = l kappa (1 + K v_x^2), from the car's stability factor."""
    return car.wheelbase * kappa * (1 + car.stability_factor * v_x**2)


def _quantities(rep):
    return [f.quantity for f in rep.findings]


# -- moved from test_follow.py ---------------------------------------------------------

def test_feasibility_road_2(car, road2):
    rep = check_feasibility(car, road2, V2)
    assert rep.feasible and rep.warnings == [] and rep.findings == ()
    assert rep.v_x_max == pytest.approx(np.sqrt(0.5 * 9.81 * 100.0), rel=1e-9)
    assert rep.max_a_y == pytest.approx(V2**2 / 100.0, rel=1e-9)
    assert rep.curvature_continuous and rep.icr_within_map
    json.dumps(rep.to_dict())
    for key in ("v_x_max", "max_delta", "max_delta_rate", "max_a_y",
                "feasible", "warnings", "findings", "a_y_limit_source"):
        assert key in rep.to_dict()


def test_feasibility_too_fast(car, road2):
    rep = check_feasibility(car, road2, 25.0)
    assert not rep.feasible
    assert any("a_y" in w for w in rep.warnings)
    with pytest.raises(InfeasibleRoadError, match="a_y"):
        follow_road(car, road2, 25.0)
    res = follow_road(car, road2, 25.0, check=False)
    assert res.feasibility.feasible is False


def test_feasibility_curvature_jump(car):
    with pytest.warns(CurvatureDiscontinuityWarning, match="curvature jumps"):
        road = Road([Line(50.0), Arc(100.0, 0.01)])
    rep = check_feasibility(car, road, 15.0)
    assert not rep.curvature_continuous and not rep.feasible
    assert rep.max_curvature_jump == pytest.approx(0.01)
    assert any("jumps" in w for w in rep.warnings)


def test_feasibility_steer_rate_limit(car, road2):
    rep = check_feasibility(car, road2, V2, delta_rate_max=1e-3)
    assert not rep.feasible and any("rate" in w for w in rep.warnings)


def test_feasibility_above_critical_speed():
    over = Vehicle.from_preset("oversteer-demo")
    road = Road([Line(100.0), Clothoid(100.0, 0.0, 1e-4), Arc(50.0, 1e-4)])
    rep = check_feasibility(over, road, 40.0)
    assert not rep.feasible and any("critical" in w for w in rep.warnings)


# -- findings are data -----------------------------------------------------------------

def test_a_finding_names_quantity_value_limit_unit_and_where(car):
    road = roads.chapter_road_1()  # its arc of radius 80 m is segment 2
    rep = check_feasibility(car, road, 20.0)
    assert _quantities(rep) == ["a_y"]
    f = rep.findings[0]
    assert f.value == pytest.approx(20.0**2 / 80.0, rel=1e-12)
    assert f.limit == pytest.approx(0.5 * G, rel=1e-12) and f.unit == "m/s^2"
    assert f.segment == 2 and f.v_x == 20.0 and f.limit_name == "a_y_max"
    assert float(road.curvature(f.s)) == pytest.approx(1 / 80.0, rel=1e-12)
    start = sum(seg.length for seg in road.segments[:2])
    assert start <= f.s <= start + road.segments[2].length
    assert rep.a_y_limit_source == "linear tire"


def test_findings_to_dict_is_json_and_sentences_render_flags_and_degrees(car, road2):
    rep = check_feasibility(car, road2, V2, delta_max=math.radians(2.0),
                            delta_rate_max=1e-3)
    assert _quantities(rep) == ["delta", "delta_rate"]
    data = json.loads(json.dumps(rep.to_dict(), allow_nan=False))
    steer = data["findings"][0]
    assert steer | {"s": None, "value": None} == {
        "quantity": "delta", "value": None, "limit": pytest.approx(math.radians(2.0)),
        "unit": "rad", "s": None, "segment": steer["segment"], "v_x": V2,
        "limit_name": "delta_max", "limit_source": None, "sentence": rep.warnings[0]}
    assert steer["value"] == pytest.approx(_static_steer(car, 0.01, V2), rel=1e-12)
    f = rep.findings[0]
    words = f.sentence(names={"delta_max": "--steer-max"}, degrees=True)
    assert words.startswith(f"static steer {math.degrees(f.value):.4g} deg exceeds "
                            "--steer-max 2 deg at s = ")
    assert "delta_max" in f.sentence() and "rad" in f.sentence()
    assert set(QUANTITIES) >= {g.quantity for g in rep.findings}


def test_a_straight_road_has_no_findings_at_any_speed_within_the_map(car):
    rep = check_feasibility(car, Road([Line(200.0)]), 59.0)
    assert rep.feasible and rep.v_x_max == math.inf and rep.icr_within_map


def test_each_check_names_its_own_finding(car):
    with pytest.warns(CurvatureDiscontinuityWarning):
        road = Road([Line(50.0), Arc(50.0, 0.01), Line(50.0)])
    rep = check_feasibility(car, road, 15.0)
    jumps = [f for f in rep.findings if f.quantity == "curvature_jump"]
    assert [(f.s, f.segment) for f in jumps] == [(50.0, 1), (100.0, 2)]
    assert [f.value for f in jumps] == [pytest.approx(0.01), pytest.approx(-0.01)]
    rate = next(f for f in rep.findings if f.quantity == "delta_rate")
    assert rate.value == math.inf and rate.s is None  # the jumps say where
    assert rep.max_delta_rate == math.inf


# -- each limit at (1 +- 1e-6) ---------------------------------------------------------

@pytest.mark.parametrize("factor", [INSIDE, OUTSIDE], ids=["inside", "outside"])
def test_a_y_at_its_limit(car, road2, factor):
    need = V2**2 / 100.0  # road 2's arc has R = 100 m
    rep = check_feasibility(car, road2, V2, a_y_max=need / factor)
    assert rep.feasible is (factor < 1)
    assert _quantities(rep) == ([] if factor < 1 else ["a_y"])


@pytest.mark.parametrize("factor", [INSIDE, OUTSIDE], ids=["inside", "outside"])
def test_steer_at_its_limit(car, road2, factor):
    need = _static_steer(car, 0.01, V2)
    rep = check_feasibility(car, road2, V2, delta_max=need / factor)
    assert rep.feasible is (factor < 1)
    assert _quantities(rep) == ([] if factor < 1 else ["delta"])


@pytest.mark.parametrize("factor", [INSIDE, OUTSIDE], ids=["inside", "outside"])
def test_steer_rate_at_its_limit(car, road2, factor):
    # on a clothoid the static steer rate is v_x * dkappa/ds * l (1 + K v_x^2)
    rate = max(abs(seg.curvature_end - seg.curvature_start) / seg.length
               for seg in road2.segments)
    need = _static_steer(car, rate * V2, V2)
    rep = check_feasibility(car, road2, V2, delta_rate_max=need / factor)
    assert rep.feasible is (factor < 1)
    assert _quantities(rep) == ([] if factor < 1 else ["delta_rate"])


@pytest.mark.parametrize("factor", [INSIDE, OUTSIDE], ids=["inside", "outside"])
@pytest.mark.parametrize("bound", [0, 1], ids=["lowest", "top"])
def test_icr_map_speed_at_its_limit(car, gentle, bound, factor):
    limit = ICR_V_X_RANGE[bound]
    v = limit * (factor if bound else 2 - factor)  # below the lowest speed is outside
    rep = check_feasibility(car, gentle, v)
    assert rep.feasible is (factor < 1) and rep.icr_within_map is (factor < 1)
    assert _quantities(rep) == ([] if factor < 1 else ["icr_speed"])
    if factor > 1:
        f = rep.findings[0]
        assert (f.value, f.limit, f.unit, f.segment) == (v, limit, "m/s", 1)


@pytest.mark.parametrize("factor", [INSIDE, OUTSIDE], ids=["inside", "outside"])
def test_critical_speed_at_its_limit(gentle, factor):
    over = Vehicle.from_preset("oversteer-demo")
    v_c = float(critical_speeds(over.params))
    v = (1 - CRITICAL_MARGIN) * v_c * factor
    if factor < 1:  # a steady state, with a tiny steer: S_kappa grows without bound at v_c
        with pytest.warns(NearCriticalSpeedWarning):
            rep = check_feasibility(over, gentle, v)
    else:
        rep = check_feasibility(over, gentle, v)
    assert rep.feasible is (factor < 1)
    assert _quantities(rep) == ([] if factor < 1 else ["critical_speed"])
    assert bool(np.isnan(rep.max_delta)) is (factor > 1)


@pytest.mark.parametrize("factor", [INSIDE, OUTSIDE], ids=["inside", "outside"])
def test_curvature_jump_at_its_tolerance(car, factor):
    kappa = 0.01
    tolerance = 1e-9 * kappa + 1e-12  # G2 within a relative 1e-9 of the largest curvature
    segments = [Arc(50.0, kappa), Arc(50.0, kappa + factor * tolerance)]
    if factor > 1:
        with pytest.warns(CurvatureDiscontinuityWarning):
            road = Road(segments)
    else:
        road = Road(segments)
    rep = check_feasibility(car, road, 10.0)
    assert rep.curvature_continuous is (factor < 1)
    assert _quantities(rep) == ([] if factor < 1 else ["curvature_jump", "delta_rate"])


@pytest.mark.parametrize("factor", [INSIDE, OUTSIDE], ids=["inside", "outside"])
def test_tire_a_y_limit_at_its_limit(fiala, road2, factor):
    v = math.sqrt(factor * 0.9 * G * 100.0)  # |a_y| = factor * mu g on road 2's arc
    rep = check_feasibility(fiala, road2, v)
    assert rep.limits["a_y_max"] == pytest.approx(0.9 * G, rel=1e-12)
    assert rep.feasible is (factor < 1)
    assert _quantities(rep) == ([] if factor < 1 else ["a_y"])


# -- the check knows the tire ----------------------------------------------------------

def test_a_saturating_tire_gives_the_handling_diagrams_limit(car, fiala):
    assert a_y_limit(car) == (0.5 * G, "linear tire")
    value, source = a_y_limit(fiala)
    assert source == "fiala tire"
    assert value == handling_diagram(fiala, 20.0, n=2).a_y_limit
    assert value == pytest.approx(0.9 * G, rel=1e-12)  # mu g: equal friction at both axles


def test_the_tires_limit_admits_a_road_the_linear_limit_refuses(car, fiala, tight):
    linear = check_feasibility(car, tight, 18.0)
    assert not linear.feasible and _quantities(linear) == ["a_y"]
    saturating = check_feasibility(fiala, tight, 18.0)
    assert saturating.feasible and saturating.a_y_limit_source == "fiala tire"
    assert saturating.v_x_max == pytest.approx(math.sqrt(0.9 * G * 50.0), rel=1e-12)
    # the controller's linear model checked with the plant's tire
    assert check_feasibility(car, tight, 18.0, plant=fiala).feasible
    # several plants: the smallest limit, here the linear one
    both = check_feasibility(car, tight, 18.0, plant=[fiala, car])
    assert both.a_y_limit_source == "linear tire" and not both.feasible
    # an explicit a_y_max wins
    given = check_feasibility(fiala, tight, 18.0, a_y_max=0.5 * G)
    assert given.a_y_limit_source == "a_y_max" and _quantities(given) == ["a_y"]
    assert given.to_dict()["findings"][0]["limit_source"] == "a_y_max"
    with pytest.raises(TypeError, match="plant must be a Vehicle"):
        check_feasibility(car, tight, 18.0, plant="fiala")


def test_follow_road_checks_with_the_plants_tire(car, fiala, tight):
    with pytest.raises(InfeasibleRoadError, match="a_y"):
        follow_road(car, tight, 18.0)
    res = follow_road(car, tight, 18.0, plant=fiala, dt=0.05)
    assert res.feasibility.feasible and res.feasibility.a_y_limit_source == "fiala tire"


def test_a_finding_sentence_names_the_tires_limit(fiala, tight):
    rep = check_feasibility(fiala, tight, 22.0)  # 9.68 m/s^2 > mu g
    f = rep.findings[0]
    assert dataclasses.astuple(f)[:4] == (
        "a_y", pytest.approx(22.0**2 / 50.0, rel=1e-12), pytest.approx(0.9 * G), "m/s^2")
    assert "the fiala tire's limit 8.829 m/s^2" in f.sentence()
    assert isinstance(f, Finding) and f.limit_source == "fiala tire"


# -- issue 18 --------------------------------------------------------------------------
@pytest.mark.parametrize("speeds", [(999.0, 1000.0), (0.001, 0.002)])
def test_valid_profiles_at_the_ends_of_the_speed_range_got_1000_1(car, speeds):
    """A profile reaching 1000 m/s or 0.001 m/s is checked, not refused at 1000.1 m/s.

    Its steer rate is the closed form along a clothoid (kappa = c s) and a profile
    linear in s: d/dt [l kappa (1 + K v^2)] = v l (kappa' (1 + K v^2) + 2 K kappa v v').
    """
    from lazyveh_ctrl.speed_profile import SpeedProfile

    c, length = 1e-3 / 100.0, 100.0
    road = Road([Clothoid(length, 0.0, c * length)])
    v0, v1 = speeds
    rep = check_feasibility(car, road, SpeedProfile([0.0, length], [v0, v1]), ds=5.0)
    s = rep.s
    v = v0 + (v1 - v0) * s / length
    wheelbase, k = car.wheelbase, car.stability_factor
    rate = v * wheelbase * (c * (1 + k * v**2) + 2 * k * (c * s) * v * (v1 - v0) / length)
    np.testing.assert_allclose(rep.v_x_samples, v, rtol=1e-12)
    np.testing.assert_allclose(rep.delta, _static_steer(car, c * s, v), rtol=1e-12)
    np.testing.assert_allclose(rep.delta_rate, rate, rtol=1e-10, atol=1e-300)


def test_road_check_vmax_1000_is_checked_not_refused(tmp_path, capsys):
    """``--speed-profile limit --vmax 1000`` reaches 1000 m/s on a long straight: exit 0."""
    from lazyveh_ctrl.cli import main

    path = tmp_path / "straight.toml"
    Road([Line(1000.0)], name="straight").write_toml(path)
    code = main(["road", "check", str(path), "--speed-profile", "limit", "--vmax", "1000"])
    out, err = capsys.readouterr()
    assert (code, err) == (0, "") and "v_x_max 1000 (1000 to 1000 m/s)" in out


_BIG = "1" * 400  # 1.1e399: float() reads it as inf


@pytest.mark.parametrize(("argv", "flag", "allowed"), [
    *[(["icr", "--x0", "0", "--y0", "50", "--ay-max", v], "--ay-max",
       "> 0 m/s^2 and at most 98.1 m/s^2")
      for v in ("inf", "Infinity", "1e309", _BIG, "1e300", "-inf")],
    (["road", "check", "chapter-road-2", "--vx", "20", "--ay-max", "98.2"], "--ay-max",
     "> 0 m/s^2 and at most 98.1 m/s^2"),
    (["road", "check", "chapter-road-2", "--vx", "20", "--steer-max", "90.5"], "--steer-max",
     "> 0 deg and at most 90 deg"),
    (["follow", "--road", "chapter-road-2", "--vx", "20", "--steer-rate-max", "1e300"],
     "--steer-rate-max", "> 0 deg/s and at most 3600 deg/s"),
    (["road", "check", "chapter-road-2", "--speed-profile", "limit", "--ax-min", "-1e300"],
     "--ax-min", "< 0 m/s^2 and at least -98.1 m/s^2"),
    (["road", "check", "chapter-road-2", "--speed-profile", "limit", "--ax-max", "Infinity"],
     "--ax-max", "> 0 m/s^2 and at most 98.1 m/s^2"),
    (["follow", "--road", "chapter-road-2", "--vx", "20", "--lane-half-width", "1e309"],
     "--lane-half-width", "> 0 m and at most 1000 m"),
])
def test_icr_ay_max_inf_is_accepted(capsys, argv, flag, allowed):
    """Every limit flag is finite and in LIMIT_RANGES, refused in one line as it is read."""
    from lazyveh_ctrl.cli import main

    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.splitlines() == [
        f"lazyveh-ctrl {' '.join(argv[:2] if argv[0] == 'road' else argv[:1])}: argument "
        f"{flag}: must be finite and {allowed}, got {argv[-1]!r}"]


def test_limit_flags_at_the_ends_of_their_ranges_are_read(capsys):
    """The included ends of LIMIT_RANGES are limits like any other (and in SI, the library's)."""
    from lazyveh_ctrl.cli import main
    from lazyveh_ctrl.core.conventions import LIMIT_RANGES

    assert main(["road", "check", "chapter-road-2", "--vx", "20", "--ay-max", "98.1",
                 "--steer-max", "90", "--steer-rate-max", "3600", "--format", "json"]) == 0
    limits = json.loads(capsys.readouterr().out)["limits"]
    assert limits == {k: LIMIT_RANGES[k][1] for k in ("a_y_max", "delta_max", "delta_rate_max")}
