"""Banked roads: the road roll phi(s) from TOML and OpenDRIVE to the plant (issue 24 item 2).

The sign convention is OpenDRIVE's superelevation (positive: the road falls to
the right), the plant's term ``-g sin(phi)`` on ``dv_y``. The independent paths:
the steady state of the banked bicycle from its force and moment balance (a
closed form written here), ``ct.dcgain`` of the linear plant, DOP853 on the
chapter's equations (``tests/reference.py``) and scenariogeneration's own
evaluation of the superelevation it wrote.
"""

import dataclasses
import json
import math
import tomllib

import control as ct
import numpy as np
import pytest
from reference import GRAVITY, piecewise_dop853

from lazyveh_ctrl import Vehicle, follow_road, opendrive, plant, roads, steering
from lazyveh_ctrl.core.model import lateral_acceleration
from lazyveh_ctrl.errors import OptionError, RoadDefinitionError
from lazyveh_ctrl.feasibility import check_feasibility
from lazyveh_ctrl.roads import Arc, Bank, Clothoid, Line, Road

CAR = Vehicle.from_preset("chapter")
K80 = 1.0 / 80.0


def _banked_arc(v=20.0, kappa=K80, ramp=40.0):
    """Line, clothoid and arc, the roll ramped along the clothoid to the bank that cancels a_y."""
    phi = math.asin(-v**2 * kappa / GRAVITY)
    bank = Bank((0.0, 20.0, 20.0 + ramp), (0.0, 0.0, phi), (0.0, phi / ramp, 0.0),
                (0.0,) * 3, (0.0,) * 3)
    return Road((Line(20.0), Clothoid(ramp, 0.0, kappa), Arc(100.0, kappa)), name="banked",
                bank=bank), phi


def _random_cars(n, seed):
    rng = np.random.default_rng(seed)
    return [dataclasses.replace(CAR, mass=rng.uniform(900, 2500), a1=rng.uniform(0.9, 1.6),
                                a2=rng.uniform(1.0, 1.8), yaw_inertia=rng.uniform(1200, 4500),
                                cornering_stiffness_front=rng.uniform(4e4, 1.2e5),
                                cornering_stiffness_rear=rng.uniform(4e4, 1.2e5))
            for _ in range(n)]


def _closed_form(car, v, kappa, phi):
    """Steady state of the banked bicycle from the force and moment balance, by hand.

    m v r = F1 + F2 - m g sin(phi), a1 F1 = a2 F2 with r = v kappa; the slips
    alpha_i = -F_i / C_i give v_y (rear) and delta (front).
    """
    m, a1, a2, c1, c2 = (car.mass, car.a1, car.a2, car.cornering_stiffness_front,
                         car.cornering_stiffness_rear)
    l = a1 + a2  # noqa: E741
    r = v * kappa
    a_plane = v**2 * kappa + GRAVITY * math.sin(phi)  # what the tires give, over m
    f1, f2 = m * a_plane * a2 / l, m * a_plane * a1 / l
    v_y = a2 * r - v * f2 / c2
    delta = (v_y + a1 * r) / v + f1 / c1
    return delta, v_y, r, a_plane


# -- the road roll on a road -------------------------------------------------
def test_toml_bank_keys_and_records_round_trip(tmp_path):
    text = """
name = "banked"
[[segments]]
type = "line"
length = 20.0
[[segments]]
type = "clothoid"
length = 40.0
curvature_start = 0.0
curvature_end = 0.0125
bank = [0.0, -0.05]
[[segments]]
type = "arc"
length = 100.0
radius = 80.0
bank = -0.05
"""
    road = Road.from_dict(tomllib.loads(text))
    assert road.banked and road.bank.s == (0.0, 20.0, 60.0)
    np.testing.assert_array_equal(road.roll([-5.0, 10.0, 40.0, 60.0, 100.0, 500.0]),
                                  [0.0, 0.0, -0.025, -0.05, -0.05, -0.05])
    assert road.roll_slope(40.0) == pytest.approx(-0.05 / 40.0, rel=1e-15)
    path = road.write_toml(tmp_path / "banked.toml")
    assert Road.from_toml(path) == road  # [[bank]] records, every digit
    flat = Road.from_dict(tomllib.loads(text.replace("bank = [0.0, -0.05]", "").replace(
        "bank = -0.05", "")))
    assert not flat.banked and flat.bank is None and float(flat.roll(50.0)) == 0.0


@pytest.mark.parametrize("extra, match", [
    ("\n[[bank]]\ns = 0.0\na = 0.1\nb = 0.0\nc = 0.0\nd = 0.0\n", r"either as \[\[bank\]\]"),
    ("", None),
])
def test_toml_bank_refusals(extra, match):
    base = '[[segments]]\ntype = "line"\nlength = 10.0\nbank = 0.1\n'
    if match is None:
        assert Road.from_dict(tomllib.loads(base)).roll(5.0) == 0.1
        return
    with pytest.raises(RoadDefinitionError, match=match):
        Road.from_dict(tomllib.loads(base + extra))


@pytest.mark.parametrize("bank, match", [
    (Bank.constant(0.8), r"bank \|phi\| must be at most 0.785398 rad .*got 0.8 rad at s = 0 m"),
    # a cubic whose peak is inside its record, not at its ends: phi(50) = 2 - 1 rad
    (Bank((0.0,), (0.0,), (0.04,), (-4e-4,), (0.0,)), r"got 1 rad at s = 50 m"),
    (Bank((0.0, 200.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)),
     r"must start before the road's end 100 m, got s = 200.0"),
])
def test_road_refuses_a_bank_too_steep_or_beyond_its_end(bank, match):
    with pytest.raises(RoadDefinitionError, match=match):
        Road((Line(100.0),), bank=bank)


@pytest.mark.parametrize("fields, match", [
    ({"s": (0.0, 0.0)}, r"s must be strictly increasing"),
    ({"a": (0.0, math.nan)}, r"a\[1\] must be finite rad, got nan"),
    ({"d": (0.0,)}, r"d must hold one value per record \(2, as s\), got 1"),
    ({"s": (-1.0, 0.0)}, r"s\[0\] must be between 0 and 1e\+07 m"),
])
def test_bank_validation_names_the_field(fields, match):
    good = dict(s=(0.0, 10.0), a=(0.0, 0.1), b=(0.0, 0.0), c=(0.0, 0.0), d=(0.0, 0.0))
    with pytest.raises(RoadDefinitionError, match=match):
        Bank(**{**good, **fields})


# -- OpenDRIVE <superelevation> ---------------------------------------------------
def _road2_banked():
    r = roads.chapter_road_2()
    j = r.joins
    phi = -0.08
    bank = Bank((0.0, j[0], j[1], j[2]), (0.0, phi, phi, 0.0),
                (phi / j[0], 0.0, -phi / (j[2] - j[1]), 0.0), (0.0,) * 4, (0.0, 0.0, 0.0, 1e-9))
    return dataclasses.replace(r, bank=bank)


def test_opendrive_superelevation_round_trip_lanes_and_range(tmp_path):
    road = _road2_banked()
    path = road.to_opendrive(tmp_path / "banked.xodr")
    back = roads.from_opendrive(path)
    assert back.bank == road.bank and back.segments == road.segments
    # a lane's centre line rolls as the cross section under it (its own arc length)
    for lane in (-1, 1):
        lane_road = roads.from_opendrive(path, lane_id=lane)
        s = np.linspace(0.0, lane_road.length, 801)
        x, y = lane_road.position(s)
        ref = road.project(x, y, s_guess=s * road.length / lane_road.length)
        assert np.max(np.abs(lane_road.roll(s) - road.roll(ref.s))) < 1e-6
    # a range of the reference line: the roll shifted by its start
    part = roads.from_opendrive(path, s_range=(100.0, 600.0))
    s = np.linspace(0.0, 500.0, 101)
    np.testing.assert_allclose(part.roll(s), road.roll(s + 100.0), rtol=0, atol=1e-15)


@pytest.mark.xdist_group("scenariogeneration")  # its import once, with test_opendrive.py's
def test_superelevation_written_by_scenariogeneration(tmp_path):
    from scenariogeneration import xodr

    peer = xodr.create_road([xodr.Line(30), xodr.Spiral(0.0, 0.02, 40), xodr.Arc(0.02, 60)],
                            id=1, left_lanes=1, right_lanes=1, lane_width=3.5)
    peer.add_superelevation(0.0, 0.0, 0.0, 0.0, 0.0)
    peer.add_superelevation(30.0, 0.0, -0.002, 0.0, 1e-7)
    peer.add_superelevation(70.0, -0.0736, 0.0, 0.0, 0.0)
    odr = xodr.OpenDrive("peer")
    odr.add_road(peer)
    odr.adjust_roads_and_lanes()
    path = tmp_path / "sg.xodr"
    odr.write_xml(str(path))
    road = roads.from_opendrive(path)
    s = np.linspace(0.0, 129.9, 300)
    theirs = np.array([peer.lateralprofile.eval_superelevation_at_s(v) for v in s])
    np.testing.assert_allclose(road.roll(s), theirs, rtol=0, atol=1e-15)


@pytest.mark.parametrize("profile, match", [
    ('<crossfall side="both" s="0" a="0.02" b="0" c="0" d="0"/>', r"<crossfall s=0> is not sup"),
    ('<shape s="0" t="-3" a="0" b="0.02" c="0" d="0"/>', r"<shape s=0> is not supported"),
    ('<superelevation s="0" a="x" b="0" c="0" d="0"/>', r"attribute a must be a finite number "
                                                        r"\[rad\], got 'x'"),
    ('<superelevation s="0" a="0.9" b="0" c="0" d="0"/>', r"<superelevation>: Bank.*|Road: bank"),
])
def test_opendrive_lateral_profiles_not_taken_are_refused(tmp_path, profile, match):
    path = roads.chapter_road_1().to_opendrive(tmp_path / "r.xodr")
    text = path.read_text().replace("<lateralProfile />", f"<lateralProfile>{profile}"
                                                          "</lateralProfile>")
    assert profile in text
    path.write_text(text)
    with pytest.raises(RoadDefinitionError, match=match):
        opendrive.read(path)


# -- the steady state on a banked road -------------------------------------------
def test_banked_steady_state_against_its_closed_form():
    cars = _random_cars(4, 2412) + [CAR]
    for car in cars:
        for v, kappa, phi in [(8.0, 0.02, -0.1), (20.0, K80, 0.05), (27.0, -0.004, 0.12),
                              (15.0, 0.0, -0.07)]:
            if not plant.below_critical(v, plant.critical_speeds(car.params)):
                continue
            delta, v_y, r, a_plane = _closed_form(car, v, kappa, phi)
            got = float(plant.steady_state_steer(car, v, kappa, phi))
            assert got == pytest.approx(delta, rel=1e-9, abs=1e-15)
            # the outputs: gains times the steer plus the roll gains times sin(phi)
            out = (plant.steady_state_gains(car, v) * got
                   + plant.roll_gains(car, v) * math.sin(phi))
            np.testing.assert_allclose(out, [v_y, r, v_y / v, a_plane, kappa], rtol=1e-9,
                                       atol=1e-13)
            # ct.dcgain of the linear plant's phi column is the roll gains
            g = ct.dcgain(plant.lateral_plant(car, v, road_roll=True))
            np.testing.assert_allclose(g[:, 1], plant.roll_gains(car, v), rtol=1e-10)


def test_at_the_speed_whose_a_y_the_bank_cancels_the_steady_steer_is_kinematic():
    for car in _random_cars(3, 7) + [CAR]:
        for v, kappa in [(12.0, 0.02), (20.0, K80), (25.0, -0.01)]:
            phi = math.asin(-v**2 * kappa / GRAVITY)
            delta = float(plant.steady_state_steer(car, v, kappa, phi))
            assert delta == pytest.approx(car.wheelbase * kappa, rel=1e-12)
            assert float(plant.roll_gains(car, v, "a_y")) * math.sin(phi) + float(
                plant.steady_state_gains(car, v, "a_y")) * delta == pytest.approx(0.0, abs=1e-12)


def test_path_model_with_road_roll_against_dop853():
    """ct.input_output_response on path_model(road_roll=True) against DOP853 on eq. (1.55)."""
    t = np.linspace(0.0, 1.5, 76)
    v = np.full(t.size, 18.0)
    delta = np.interp(t, [0.0, 0.3, 1.5], [0.0, 0.02, 0.02])
    phi = np.interp(t, [0.0, 0.6, 1.0, 1.5], [0.0, -0.1, -0.1, 0.05])
    x0 = np.array([0.1, 0.02, 1.0, -2.0, 0.3])
    sys = plant.path_model(CAR, road_roll=True)
    assert sys.input_labels == ["v_x", "delta", "phi"]
    resp = ct.input_output_response(sys, t, [v, delta, phi], x0,
                                    solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-10})
    ref = piecewise_dop853(CAR.params, t, v, delta, x0, phi=phi)
    np.testing.assert_allclose(resp.states, ref, rtol=0, atol=2e-8)
    # the a_y output is the tires' force over m: dv_y/dt + r v_x + g sin(phi)
    a_y = resp.outputs[resp.output_labels.index("a_y")]
    a, b = _matrices(CAR, 18.0)
    dv_y = a[0, 0] * ref[0] + a[0, 1] * ref[1] + b[0] * delta - GRAVITY * np.sin(phi)
    np.testing.assert_allclose(a_y, dv_y + ref[1] * 18.0 + GRAVITY * np.sin(phi), atol=1e-7)
    # the LPV plant takes the same term: its derivatives against the chapter's (1.14) + roll
    lpv = plant.lateral_plant_lpv(CAR, road_roll=True)
    for k in (0, 40, 75):
        want = (a @ ref[:2, k] + b * delta[k])
        want[0] -= GRAVITY * math.sin(phi[k])
        np.testing.assert_allclose(lpv.dynamics(t[k], ref[:2, k], [18.0, delta[k], phi[k]]),
                                   want, rtol=1e-13, atol=1e-15)


def _matrices(car, v):
    from lazyveh_ctrl.core.model import state_matrices

    return state_matrices(car.params, v)


# -- the static law and the road check ----------------------------------------------
def test_static_law_compensates_the_bank_and_its_nominal_takes_it():
    road, phi = _banked_arc()
    v = 20.0
    t = np.linspace(0.0, road.length / v, 801)
    ff = steering.feedforward(CAR, road, v, t, "static")
    # on the arc, at the speed whose a_y the bank cancels: the kinematic steer l kappa
    on_arc = v * t >= 60.0
    np.testing.assert_allclose(ff.delta[on_arc], CAR.wheelbase * K80, rtol=1e-12)
    # the nominal response settles on the banked steady state (closed form)
    delta, v_y, r, _ = _closed_form(CAR, v, K80, phi)
    assert ff.v_y[-1] == pytest.approx(v_y, rel=1e-6) and ff.r[-1] == pytest.approx(r, rel=1e-6)
    np.testing.assert_allclose(ff.roll, road.roll(v * t), rtol=0, atol=0)
    # on the flat road the same law steers kappa / S_kappa, unchanged
    flat = steering.feedforward(CAR, dataclasses.replace(road, bank=None), v, t, "static")
    assert flat.roll is None
    assert flat.delta[-1] == pytest.approx(K80 / float(plant.steady_state_gains(CAR, v, "kappa")),
                                           rel=1e-15)

    # the inverse law: the model's own path curvature, (a_y - g sin(phi)) / v^2 with a_y the
    # tires' force over m, is the road's (its nominal under the steer held linearly)
    # (the hold's error falls as dt^2: 1.1e-7 1/m at dt = 0.01 s, 4.3e-9 at 0.002 s)
    fine = np.linspace(0.0, road.length / v, 4001)
    inv = steering.feedforward(CAR, road, v, fine, "inverse")
    a_y = lateral_acceleration(CAR.params, v, inv.v_y, inv.r, inv.delta)
    kappa_path = (a_y - GRAVITY * np.sin(inv.roll)) / v**2
    np.testing.assert_allclose(kappa_path, road.curvature(v * fine), rtol=0, atol=1e-8)
    assert inv.delta[-1] == pytest.approx(CAR.wheelbase * K80, rel=1e-6)  # kinematic again
    # the flat road's inverse on this road would steer for a_y = v^2 kappa
    flat_inv = steering.feedforward(CAR, dataclasses.replace(road, bank=None), v, t, "inverse")
    assert flat_inv.delta[-1] > 1.4 * inv.delta[-1]


def test_road_check_counts_a_y_relative_to_the_road_plane():
    road, phi = _banked_arc()
    rep = check_feasibility(CAR, road, 20.0)
    flat = check_feasibility(CAR, dataclasses.replace(road, bank=None), 20.0)
    assert not flat.feasible and [f.quantity for f in flat.findings] == ["a_y"]
    assert rep.feasible and rep.findings == ()
    on_arc = rep.s > 60.0
    np.testing.assert_allclose(rep.a_y[on_arc], 0.0, atol=1e-12)
    np.testing.assert_allclose(rep.delta[on_arc], CAR.wheelbase * K80, rtol=1e-12)
    # the highest speed: |v^2 kappa + g sin(phi)| <= 4.905 on the arc
    assert rep.v_x_max == pytest.approx(math.sqrt((4.905 - GRAVITY * math.sin(phi)) / K80),
                                        rel=1e-12)
    # the steer rate on the ramp: v d(delta)/ds of the closed form, by a central difference
    s0, h = 40.0, 1e-4
    d = [_closed_form(CAR, 20.0, K80 * (s - 20.0) / 40.0, float(road.roll(s)))[0]
         for s in (s0 - h, s0 + h)]
    i = int(np.argmin(np.abs(rep.s - s0)))
    assert rep.delta_rate[i] == pytest.approx(20.0 * (d[1] - d[0]) / (2 * h), rel=1e-6)
    # a bank the wrong way round asks the tires for more
    adverse = dataclasses.replace(road, bank=Bank.constant(-phi))
    bad = check_feasibility(CAR, adverse, 20.0)
    assert bad.max_a_y == pytest.approx(20.0**2 * K80 - GRAVITY * math.sin(phi), rel=1e-12)


# -- following a banked road ------------------------------------------------------
def test_open_loop_on_a_banked_road_against_dop853():
    """The kernel's plant takes -g sin(phi(s_ref)): against DOP853 on eq. (1.55) with the roll."""
    road, _ = _banked_arc(ramp=20.0)
    road = Road(road.segments[:2] + (Arc(20.0, K80),), name="short", bank=road.bank)
    res = follow_road(CAR, road, 20.0, law="static", feedback=None)
    t = res.time
    x0 = np.array([0.0, 0.0, *road.position(0.0), 0.0])
    ref = piecewise_dop853(CAR.params, t, np.full(t.size, 20.0), res.delta, x0,
                           phi=road.roll(20.0 * t))
    got = np.asarray(res.response.states)
    assert np.max(np.abs(got[:4] - ref[:4])) < 5e-9 and np.max(np.abs(got[4] - ref[4])) < 1e-10
    # the bank matters: the same steer on the flat road ends decimetres away
    flat = piecewise_dop853(CAR.params, t, np.full(t.size, 20.0), res.delta, x0)
    assert np.hypot(*(flat[2:4, -1] - ref[2:4, -1])) > 0.1


def test_a_car_in_its_banked_steady_turn_stays_on_the_road():
    """Starting on a banked arc: the steady turn on the rolled road, held by the static law."""
    road = Road((Arc(60.0, 0.01),), name="banked arc", bank=Bank.constant(-0.04))
    res = follow_road(CAR, road, 18.0, law="static", feedback="lqr")
    # as close as on the flat arc (3.7e-5 m there: the CG's path is not the chapter's
    # kappa = r / v_x exactly, eq. 1.38), the steer and a_y those of the closed form
    assert res.max_cross_track_error < 2e-5
    delta, v_y, _, a_plane = _closed_form(CAR, 18.0, 0.01, -0.04)
    np.testing.assert_allclose(res.delta, delta, rtol=1e-5)
    assert res.delta[0] == pytest.approx(delta, rel=1e-12)  # it starts in the steady turn
    assert res.max_a_y == pytest.approx(abs(a_plane), rel=1e-5)  # relative to the road plane


def test_python_control_closed_loop_takes_the_road_roll():
    """closed_loop_system on a banked road: the plant's dv_y/dt gains -g sin(phi(s_ref))."""
    road, _ = _banked_arc()
    flat = dataclasses.replace(road, bank=None)
    banked_sys = steering.closed_loop_system(CAR, road)
    flat_sys = steering.closed_loop_system(CAR, flat)
    rng = np.random.default_rng(24)
    for s_ref in (10.0, 40.0, 90.0, 500.0):
        x = np.concatenate([rng.normal(size=2) * 0.1, [*road.position(s_ref)], [0.0], [s_ref]])
        x[4] = float(road.heading(s_ref))
        u = np.concatenate([[20.0, 0.01], rng.normal(size=4) * 0.01])
        diff = banked_sys.dynamics(0.0, x, u) - flat_sys.dynamics(0.0, x, u)
        want = np.zeros(x.size)
        want[0] = -GRAVITY * math.sin(float(road.roll(s_ref)))
        np.testing.assert_allclose(diff, want, rtol=1e-14, atol=1e-15)
        np.testing.assert_array_equal(banked_sys.output(0.0, x, u), flat_sys.output(0.0, x, u))


@pytest.mark.parametrize("options, match", [
    (dict(feedback="lqr", law="inverse", actuator="lag"),
     r"the inverse law that knows an actuator does not take road roll"),
    (dict(feedback=None, engine="scipy"), r"follow_road\(engine='scipy'\) in open loop does "
                                          r"not take road roll"),
    (dict(feedback="mpc"), r"follow_road\(feedback='mpc'\) does not take road roll"),
    (dict(feedback="lqr", v_x="profile", actuator="lag"),
     r"a law that knows an actuator along a speed profile does not take road roll"),
])
def test_what_does_not_take_road_roll_refuses_a_banked_road(options, match):
    from lazyveh_ctrl.speed_profile import SpeedProfile

    road, _ = _banked_arc()
    kw = dict(options)
    v = kw.pop("v_x", 20.0)
    if v == "profile":
        v = SpeedProfile([0.0, road.length], [20.0, 20.0])
    if kw.get("actuator") == "lag":
        from lazyveh_ctrl.actuator import Actuator

        kw["actuator"] = Actuator(tau_s=0.1)
    # every refusal names what takes the road roll, but the MPC's own (mpc.follow_mpc)
    takes = "" if kw.get("feedback") == "mpc" else r".*road roll is taken by"
    with pytest.raises(OptionError, match=match + takes):
        follow_road(CAR, road, v, law=kw.pop("law", "static"), **kw)


def _mild_bank():
    """The banked arc with a 0.1 rad bank, ramped along the clothoid."""
    bank = Bank((0.0, 20.0, 60.0), (0.0, 0.0, -0.1), (0.0, -0.1 / 40.0, 0.0), (0.0,) * 3,
                (0.0,) * 3)
    return Road((Line(20.0), Clothoid(40.0, 0.0, K80), Arc(100.0, K80)), name="mild",
                bank=bank)


def test_limit_profile_and_following_it_on_a_banked_road():
    from lazyveh_ctrl import speed_profile
    from lazyveh_ctrl.errors import SpeedProfileError

    road = _mild_bank()
    prof = speed_profile.limit(CAR, road, a_y_max=4.0, a_x_min=-2.0, a_x_max=1.0, v_x_max=30.0)
    # on the arc: v^2 kappa + g sin(phi) = a_y_max, the bank leaning into the curve
    assert float(prof(150.0)) == pytest.approx(
        math.sqrt((4.0 + GRAVITY * math.sin(0.1)) / K80), rel=1e-12)
    rep = check_feasibility(CAR, road, prof, a_y_max=4.0)
    assert rep.feasible and rep.max_a_y <= 4.0 * (1 + 1e-9)
    res = follow_road(CAR, road, prof, law="inverse", feedback="lqr")
    assert res.max_cross_track_error < 5e-4  # 0.14 mm
    # the law's own model: its path curvature (a_y - g sin(phi) - beta a_x) / v^2 is the road's
    ff = res.feedforward
    a_y = lateral_acceleration(CAR.params, ff.v_x, ff.v_y, ff.r, ff.delta)
    kappa_path = (a_y - GRAVITY * np.sin(ff.roll) - ff.v_y / ff.v_x * ff.a_x) / ff.v_x**2
    np.testing.assert_allclose(kappa_path, road.curvature(res.s_ref), rtol=0, atol=1e-6)
    with pytest.raises(SpeedProfileError, match=r"a_y_max = 0.5 m/s\^2 is below the road's own "
                                                r"g sin\(phi\) = 0.5001 m/s\^2 at s = 40.4 m "
                                                r"\(bank -0.051 rad\): a car slow enough"):
        speed_profile.limit(CAR, road, a_y_max=0.5, a_x_min=-2.0, a_x_max=1.0, v_x_max=30.0)


def test_cli_road_check_and_follow_on_a_banked_road(tmp_path, capsys):
    from lazyveh_ctrl import cli

    road, phi = _banked_arc()
    path = road.write_toml(tmp_path / "banked.toml")
    assert cli.main(["road", "check", str(path), "--vx", "20", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["feasible"] and data["max_phi"] == pytest.approx(abs(phi), rel=1e-15)
    assert data["units"]["max_phi"] == "rad" and data["max_a_y"] < 0.1
    assert cli.main(["road", "check", str(path), "--vx", "20"]) == 0
    table = capsys.readouterr().out
    assert "max road roll |phi|" in table and "max a_y (road plane)" in table
    csv = tmp_path / "check.csv"
    assert cli.main(["road", "check", str(path), "--vx", "20", "--csv", str(csv)]) == 0
    capsys.readouterr()
    header = csv.read_text().splitlines()[0]
    assert header.split(",")[-1].startswith("phi")
    assert cli.main(["follow", "--road", str(path), "--vx", "20", "--law", "inverse",
                     "--feedback", "lqr", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["max_cross_track_error"] < 1e-3
    # a saturating tire takes the roll too (it was refused before): the library's run
    assert cli.main(["follow", "--road", str(path), "--vx", "20", "--law", "static",
                     "--feedback", "lqr", "--tire", "fiala", "--mu", "0.9",
                     "--format", "json"]) == 0
    from lazyveh_ctrl import Tire

    lib = follow_road(dataclasses.replace(CAR, tire=Tire("fiala", mu=0.9)), road, 20.0,
                      law="static", feedback="lqr")
    got = json.loads(capsys.readouterr().out)
    assert got["max_cross_track_error"] == pytest.approx(lib.max_cross_track_error, rel=1e-12)


def test_metrics_only_kernel_on_a_banked_road_is_follow_roads():
    """The kernel's metrics-only mode (what sweep('follow') runs) takes the roll too."""
    from lazyveh_ctrl.core import closedloop
    from lazyveh_ctrl.follow import FollowOptions, prepare_follow

    road, _ = _banked_arc(ramp=20.0)
    road = Road(road.segments[:2] + (Arc(20.0, K80),), name="short", bank=road.bank)
    car = dataclasses.replace(CAR, mass=1400.0)
    setup = prepare_follow(CAR, road, 20.0, FollowOptions(law="static", feedback="lqr"), car)
    got = closedloop.closed_loop_metrics(setup.kernel, car.params,
                                         setup.initial_errors(car.params)[0])
    ref = follow_road(CAR, road, 20.0, law="static", feedback="lqr", plant=car)
    np.testing.assert_allclose(got.max_cross_track_error, ref.max_cross_track_error, rtol=1e-12)
    np.testing.assert_allclose(got.max_a_y, ref.max_a_y, rtol=1e-12)


# -- the saturating tire on a banked road (nonlinear.py's road roll) ------------------------
def _saturating(model="fiala"):
    from lazyveh_ctrl import Tire

    tire = (Tire("fiala", mu=0.9) if model == "fiala" else
            Tire("pacejka", mu=1.0, C_front=1.3, E_front=-0.5, C_rear=1.45, E_rear=0.3))
    return dataclasses.replace(CAR, tire=tire)


@pytest.mark.parametrize("model", ["fiala", "pacejka"])
def test_banked_nonlinear_steady_turn_against_a_root_solve(model):
    """nonlinear_steady_turn_banked against fsolve on nonlinear_rhs(phi=) at r = v kappa."""
    from scipy.optimize import fsolve

    from lazyveh_ctrl.nonlinear import nonlinear_rhs, nonlinear_steady_turn_banked

    car = _saturating(model)
    law = car.tire.law_params()
    for v, kappa, phi in ((20.0, 0.02, 0.05), (15.0, -0.03, 0.08), (25.0, 0.008, -0.1)):
        def balance(x, v=v, kappa=kappa, phi=phi):
            states = np.array([x[0], v * kappa, 0.0, 0.0, 0.0])
            return nonlinear_rhs(model, car.params, law, states, v, x[1], phi=phi)[:2]

        # a start from the flat road's linear steady state: an independent path
        root, info, ok, msg = fsolve(balance, [0.0, car.wheelbase * kappa], xtol=1e-13,
                                     full_output=True)
        assert np.max(np.abs(info["fvec"])) < 1e-9, msg
        v_y, r, delta = nonlinear_steady_turn_banked(car, v, kappa, phi)
        assert r == v * kappa
        np.testing.assert_allclose([v_y, delta], root, rtol=0, atol=1e-9)
        # the bank matters: the flat road's steady turn is far from it
        flat = fsolve(lambda x, v=v, kappa=kappa: balance(x, v, kappa, 0.0), root, xtol=1e-13)
        assert abs(flat[1] - delta) > 1e-3
    # at the speed whose a_y the bank cancels: no tire force, the kinematic steer l kappa
    v_y, r, delta = nonlinear_steady_turn_banked(car, 20.0, 0.01, math.asin(-4.0 / GRAVITY))
    assert delta == pytest.approx(car.wheelbase * 0.01, abs=1e-15)
    assert v_y == pytest.approx(car.a2 * r, abs=1e-15)


def test_saturating_plant_on_a_banked_road_against_dop853():
    """The kernel's saturating path takes -g sin(phi(s_ref)): against DOP853 on nonlinear_rhs."""
    from scipy.integrate import solve_ivp

    from lazyveh_ctrl.nonlinear import nonlinear_rhs

    car = _saturating()
    law = car.tire.law_params()
    phi1 = math.asin(-0.5 * 20.0**2 * K80 / GRAVITY)  # half the a_y the bank cancels
    bank = Bank((0.0, 5.0, 15.0), (0.0, 0.0, phi1), (0.0, phi1 / 10.0, 0.0), (0.0,) * 3,
                (0.0,) * 3)
    road = Road((Line(5.0), Clothoid(10.0, 0.0, K80), Arc(10.0, K80)), name="short", bank=bank)
    res = follow_road(CAR, road, 20.0, law="static", feedback=None, plant=car)
    t = res.time
    x0 = np.array([0.0, 0.0, *road.position(0.0), 0.0])

    phi = road.roll(20.0 * t)  # linear in s between the samples (the ramp's record)

    def rhs(tt, x):
        return nonlinear_rhs("fiala", car.params, law, x, 20.0, float(np.interp(tt, t, res.delta)),
                             phi=float(np.interp(tt, t, phi)))

    # one piece: the steer interpolated kinks at every sample anyway
    ref = solve_ivp(rhs, (t[0], t[-1]), x0, method="DOP853", rtol=1e-10, atol=1e-12,
                    t_eval=t).y
    got = np.asarray(res.response.states)
    # the kernel's RK4 (3.8e-9 m, 1.6e-10 rad measured)
    assert np.max(np.abs(got[:4] - ref[:4])) < 1e-8 and np.max(np.abs(got[4] - ref[4])) < 1e-9
    # the bank matters: the same run on the flat road ends 0.22 m away
    flat = follow_road(CAR, dataclasses.replace(road, bank=None), 20.0, law="static",
                       feedback=None, plant=car)
    assert np.hypot(*(np.asarray(flat.response.states)[2:4, -1] - ref[2:4, -1])) > 0.1


def test_saturating_plant_in_its_banked_steady_turn():
    """On a banked arc: the Fiala plant starts and stays in its banked steady turn."""
    from lazyveh_ctrl.nonlinear import nonlinear_steady_turn_banked

    car = _saturating()
    road = Road((Arc(60.0, 0.01),), name="banked arc", bank=Bank.constant(-0.04))
    res = follow_road(CAR, road, 18.0, law="static", feedback="lqr", plant=car)
    v_y, r, delta = nonlinear_steady_turn_banked(car, 18.0, 0.01, -0.04)
    states = np.asarray(res.response.states)
    assert (states[0, 0], states[1, 0]) == (v_y, r)  # it starts in the steady turn
    # the linear law's steer is corrected by the LQR to the plant's own banked steady steer
    assert res.delta[-1] == pytest.approx(delta, rel=1e-4)
    assert abs(res.delta[-1] - delta) < 0.1 * abs(res.delta[0] - delta)
    # a_y relative to the road plane, the tires' v^2 kappa + g sin(phi), once settled
    a_y = np.asarray(res.response.outputs)[res.response.output_labels.index("a_y")]
    assert a_y[-1] == pytest.approx(18.0**2 * 0.01 + GRAVITY * math.sin(-0.04), rel=1e-4)


@pytest.mark.parametrize("cg_height", [None, 0.55])
def test_nonlinear_path_model_takes_the_road_roll(cg_height):
    """nonlinear_path_model(road_roll=True): -g sin(phi) on dv_y, its banked steady turn still.

    ct.input_output_response from the banked steady turn (by the root of the
    balance, nonlinear_steady_turn_banked) holds v_y and r; the flat road's
    dynamics differ by exactly -g sin(phi) in dv_y.
    """
    from lazyveh_ctrl import Tire
    from lazyveh_ctrl.nonlinear import nonlinear_path_model, nonlinear_steady_turn_banked

    car = dataclasses.replace(CAR, tire=Tire("fiala", mu=0.9, cg_height=cg_height))
    banked = nonlinear_path_model(car, road_roll=True)
    flat = nonlinear_path_model(car)
    extra = [0.0] if cg_height is not None else []
    assert banked.input_labels == ["v_x", "delta", "phi"] + (["a_x"] if extra else [])
    v, kappa, phi = 20.0, 0.02, 0.06
    v_y, r, delta = nonlinear_steady_turn_banked(car, v, kappa, phi)
    x = np.array([v_y, r, 0.0, 0.0, 0.3])
    diff = banked.dynamics(0.0, x, [v, delta, phi, *extra]) - flat.dynamics(0.0, x,
                                                                             [v, delta, *extra])
    np.testing.assert_array_equal(diff[1:], 0.0)
    assert diff[0] == pytest.approx(-GRAVITY * math.sin(phi), rel=1e-14)
    t = np.linspace(0.0, 1.0, 11)
    u = np.array([np.full(t.size, q) for q in (v, delta, phi, *extra)])
    res = ct.input_output_response(banked, t, u, x, solve_ivp_method="DOP853",
                                   solve_ivp_kwargs=dict(rtol=1e-12, atol=1e-12))
    np.testing.assert_allclose(res.states[0], v_y, rtol=0, atol=1e-10)
    np.testing.assert_allclose(res.states[1], r, rtol=0, atol=1e-10)
    a_y = res.outputs[res.output_labels.index("a_y")]
    np.testing.assert_allclose(a_y, v**2 * kappa + GRAVITY * math.sin(phi), rtol=1e-9)


def test_sweep_of_a_saturating_car_on_a_banked_road_is_follow_roads():
    """sweep('follow') (the kernel's metrics-only mode with the tire law) on a banked road."""
    from lazyveh_ctrl import sweep

    car = _saturating()
    road, _ = _banked_arc(ramp=20.0)
    road = Road(road.segments[:2] + (Arc(20.0, K80),), name="short", bank=road.bank)
    masses = [1400.0, 1600.0]
    res = sweep("follow", car, grid={"mass": masses}, road=road, v_x=20.0, law="static",
                feedback="lqr")
    plants = [dataclasses.replace(car, mass=m) for m in masses]
    runs = follow_road(car, road, 20.0, law="static", feedback="lqr", plant=plants)
    got = [r["max_cross_track_error"] for r in res.records]
    np.testing.assert_allclose(got, runs.max_cross_track_error, rtol=1e-12)
    assert got[0] != got[1]  # each plant its own run
