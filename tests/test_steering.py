"""Steering laws, inverse feed-forward, path-error model, LQR schedule, loop margins."""

import control as ct
import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, roads, steering
from lazyveh_ctrl.core.closedloop import foh_response, path_errors
from lazyveh_ctrl.errors import (
    LazyVehError,
    NonMinimumPhaseError,
    OperatingPointError,
    OptionError,
)
from lazyveh_ctrl.plant import lateral_plant, steady_state_gains, vehicle_params


def test_path_curvature_tf_is_biproper_with_dc_gain_s_kappa(chapter_car):
    p = steering.path_curvature_tf(chapter_car, 22.0)
    assert p.input_labels == ["delta"] and p.output_labels == ["kappa_path"]
    assert abs(ct.ss(p).D[0, 0]) > 0
    s_kappa = steady_state_gains(chapter_car, 22.0, "kappa")
    assert float(ct.dcgain(p)) == pytest.approx(s_kappa, rel=1e-12)
    # two paths: a_y / v_x^2 of the state-space plant at some frequency
    g = lateral_plant(chapter_car, 22.0)["a_y", "delta"]
    w = 3.7j
    assert complex(p(w)) == pytest.approx(complex(g(w)) / 22.0**2, rel=1e-10)


def test_inverse_system_is_the_inverse(chapter_car):
    inv = steering.inverse_system(chapter_car, 22.0)
    p = steering.path_curvature_tf(chapter_car, 22.0)
    for w in (0.0, 0.5j, 5.0j, 50.0j):
        assert complex(inv(w)) * complex(p(w)) == pytest.approx(1.0, rel=1e-10)
    assert np.all(np.real(inv.poles()) < 0)
    np.testing.assert_allclose(np.sort_complex(inv.poles()), np.sort_complex(p.zeros()),
                               rtol=1e-9)


def test_non_minimum_phase_is_refused():
    nmp = ct.tf([1.0, -2.0], [1.0, 3.0])
    with pytest.raises(NonMinimumPhaseError, match=r"2\."):
        steering.invert_biproper(nmp)
    with pytest.raises(LazyVehError, match="biproper"):
        steering.invert_biproper(ct.tf([1.0], [1.0, 1.0]))


def test_inverse_system_names_speed_in_error(monkeypatch, chapter_car):
    # a_y/delta of a positive bicycle is minimum phase at every speed (all numerator
    # coefficients positive); force an unstable zero to check the message
    monkeypatch.setattr(steering, "path_curvature_tf",
                        lambda v, s: ct.tf([1.0, -1.0, 4.0], [1.0, 2.0, 5.0]))
    with pytest.raises(NonMinimumPhaseError, match="v_x = 22 m/s"):
        steering.inverse_system(chapter_car, 22.0)


@pytest.mark.parametrize("v_x", [5.0, 15.0, 22.0, 35.0])
def test_chapter_car_zeros_are_stable(chapter_car, v_x):
    assert np.all(np.real(steering.path_curvature_tf(chapter_car, v_x).zeros()) < 0)


def test_bad_speed_raises(chapter_car):
    with pytest.raises(OperatingPointError, match="v_x"):
        steering.inverse_system(chapter_car, 0.0)


def test_foh_response_matches_forced_response(chapter_car):
    sys = lateral_plant(chapter_car, 20.0)
    t = np.linspace(0, 3, 31)
    u = np.sin(2 * t) * 0.02
    x, y = foh_response(sys.A, sys.B, sys.C, sys.D, t, u[None], [0.1, 0.01])
    ref = ct.forced_response(sys, t, u, X0=[0.1, 0.01])
    np.testing.assert_allclose(y, ref.outputs, rtol=1e-9, atol=1e-12)
    # a non-uniform grid whose input is the same piecewise-linear signal
    ramp_t = np.linspace(0, 3, 7)
    ramp_u = 0.01 * ramp_t
    _, y_fine = foh_response(sys.A, sys.B, sys.C, sys.D, t, np.interp(t, ramp_t, ramp_u)[None],
                             [0, 0])
    _, y_coarse = foh_response(sys.A, sys.B, sys.C, sys.D, ramp_t, ramp_u[None], [0, 0])
    np.testing.assert_allclose(y_coarse, y_fine[:, ::5], rtol=1e-9, atol=1e-13)


def test_preview_time_is_the_path_curvature_lag(chapter_car):
    from lazyveh_ctrl.core.conventions import OUTPUTS
    from lazyveh_ctrl.plant import lag_times

    tau = lag_times(chapter_car, 22.0)
    assert steering.preview_time(chapter_car, 22.0) == tau[OUTPUTS.index("a_y")]
    assert steering.preview_time(chapter_car, 22.0, "yaw") == tau[OUTPUTS.index("kappa")]
    with pytest.raises(OptionError, match="lag must be one of 'path', 'yaw'; got 'nope'"):
        steering.preview_time(chapter_car, 22.0, "nope")


def test_static_feedforward_is_the_chapter_law(chapter_car):
    road = roads.chapter_road_2()
    t = np.linspace(0, 5, 51)
    ff = steering.feedforward(chapter_car, road, 22.0, t, "static")
    s_kappa = steady_state_gains(chapter_car, 22.0, "kappa")
    np.testing.assert_allclose(ff.delta, road.curvature(22.0 * t) / s_kappa, rtol=1e-14)


def test_inverse_feedforward_drives_model_curvature_to_road(chapter_car):
    """Nominal model under the inverse law: a_y / v_x^2 equals the road curvature."""
    road = roads.chapter_road_2()
    v = 22.0
    t = np.union1d(np.linspace(0, 20, 2001), road.joins / v)
    t = t[t <= 20]
    ff = steering.feedforward(chapter_car, road, v, t, "inverse")
    g = lateral_plant(chapter_car, v)
    a_y = g.C[3] @ np.vstack([ff.v_y, ff.r]) + g.D[3, 0] * ff.delta
    np.testing.assert_allclose(a_y / v**2, road.curvature(v * t), atol=5e-8)


def test_path_error_model_matches_rajamani(chapter_car):
    m, a1, a2, iz, c1, c2 = chapter_car.params
    v = 22.0
    sys = steering.path_error_model(chapter_car, v, road_input=True)
    assert sys.input_labels == ["delta", "r_des"]
    # Rajamani (2.45) with 2 C_alpha_f = C1, 2 C_alpha_r = C2
    a = np.array([
        [0, 1, 0, 0],
        [0, -(c1 + c2) / (m * v), (c1 + c2) / m, (-c1 * a1 + c2 * a2) / (m * v)],
        [0, 0, 0, 1],
        [0, -(c1 * a1 - c2 * a2) / (iz * v), (c1 * a1 - c2 * a2) / iz,
         -(c1 * a1**2 + c2 * a2**2) / (iz * v)],
    ])
    b1 = np.array([0, c1 / m, 0, c1 * a1 / iz])
    b2 = np.array([0, -(c1 * a1 - c2 * a2) / (m * v) - v, 0,
                   -(c1 * a1**2 + c2 * a2**2) / (iz * v)])
    np.testing.assert_allclose(sys.A, a, rtol=1e-12)
    np.testing.assert_allclose(sys.B[:, 0], b1, rtol=1e-12)
    np.testing.assert_allclose(sys.B[:, 1], b2, rtol=1e-12)
    assert sys.state_labels == list(steering.ERROR_STATES)


def test_ct_lqr_on_the_error_model_gives_lqr_gain(chapter_car):
    # python-control's own design on the model as returned: the steer is its only input
    q = np.diag([1 / 0.02**2, 1 / 0.2**2, 1 / 0.02**2, 1 / 0.2**2])  # steering.BRYSON
    r = 1 / 0.01**2
    e = steering.path_error_model(chapter_car, 22.0)
    assert e.input_labels == ["delta"]
    k, _, _ = ct.lqr(e, q, r)
    gain = steering.lqr_gain(chapter_car, 22.0)
    assert gain.shape == (1, 4)
    np.testing.assert_allclose(gain, k, rtol=1e-12)
    # with the road's yaw rate as a second input, the steer's column is its system
    full = steering.path_error_model(chapter_car, 22.0, road_input=True)
    k_col, _, _ = ct.lqr(full[:, "delta"], q, r)
    np.testing.assert_allclose(gain, k_col, rtol=1e-12)
    # other weights change it: the gain is the design, not a constant
    other = steering.lqr_gain(chapter_car, 22.0, bryson={"e_y": 0.2})
    np.testing.assert_allclose(other, ct.lqr(e, np.diag([25.0, 25, 2500, 25]), r)[0],
                               rtol=1e-12)


def test_path_errors_on_road_are_zero():
    road = roads.chapter_road_2()
    s = np.linspace(0, 800, 9)
    smp = road.evaluate(s)
    x = np.array([np.zeros_like(s), 22.0 * smp.kappa, smp.x, smp.y, smp.heading])
    e = path_errors(x, 22.0, (smp.x, smp.y, smp.heading, smp.kappa))
    np.testing.assert_allclose(e, 0.0, atol=1e-12)


def test_lqr_closed_loop_is_stable_and_margins(chapter_car):
    design = steering.lqr_schedule(chapter_car)
    for v in (8.0, 22.0, 35.0):
        k = design.gain(v)
        sys = steering.path_error_model(chapter_car, v)
        acl = sys.A - sys.B[:, :1] @ k[None]
        assert np.all(np.linalg.eigvals(acl).real < 0)
        loop = steering.loop_transfer(chapter_car, v, design=design)
        _, pm, _, _, wgc, _ = ct.stability_margins(loop)
        assert pm >= 60.0 - 1e-6  # LQR guarantee at the plant input
        # independent path: K (sI - A)^-1 B at the crossover
        lw = k @ np.linalg.solve(1j * wgc * np.eye(4) - sys.A, sys.B[:, 0])
        assert abs(lw) == pytest.approx(1.0, rel=1e-6)


def test_gain_schedule_interpolates(chapter_car):
    design = steering.lqr_schedule(chapter_car, [10.0, 20.0, 30.0])
    np.testing.assert_allclose(design.gain(20.0), steering.lqr_gain(chapter_car, 20.0)[0],
                               strict=True)
    np.testing.assert_allclose(design.gain(15.0), 0.5 * (design.gains[0] + design.gains[1]))
    gains, points = design.schedule
    assert len(gains) == 3 and gains[0].shape == (1, 5)


def test_state_feedback_controller_matches_gain(chapter_car):
    design = steering.lqr_schedule(chapter_car)
    ctrl = steering.state_feedback(chapter_car, design)
    e = np.array([0.1, -0.02, 0.01, 0.03])
    ref = np.array([0.0, 0.0, 0.005, 0.0])
    u = np.concatenate([ref, [22.0], [0.02], e, [22.0]])
    out = ctrl.output(0.0, [], u)
    assert float(out[0]) == pytest.approx(0.02 - design.gain(22.0) @ (e - ref), rel=1e-9)


def test_bad_bryson_bounds_and_schedule_raise(chapter_car):
    with pytest.raises(OptionError, match="bryson key must be one of 'e_y', 'e_y_dot', "
                                          "'e_psi', 'e_psi_dot', 'delta'; got 'e_z'"):
        steering.lqr_gain(chapter_car, 20.0, bryson={"e_z": 1.0})
    with pytest.raises(OptionError, match=r"bryson\['delta'\] must be finite and > 0 rad"):
        steering.lqr_schedule(chapter_car, bryson={"delta": -0.01})
    with pytest.raises(OperatingPointError, match="increasing"):
        steering.lqr_schedule(chapter_car, v_x=[20.0, 10.0])


def test_laws_validated():
    car = Vehicle.from_preset("chapter")
    with pytest.raises(OptionError, match="law must be one of 'static', 'preview', 'inverse'; "
                                          "got 'magic'"):
        steering.feedforward(car, roads.chapter_road_2(), 22.0, [0.0, 1.0], "magic")
    with pytest.raises(OptionError, match="lag must be one of"):
        steering.feedforward(car, roads.chapter_road_2(), 22.0, [0.0, 1.0], "preview",
                             lag="roll")


def test_closed_loop_system_takes_the_plant_as_params(chapter_car):
    # one interconnection, the plant as python-control params (steering-gainsched.py):
    # the same response as a system built for that plant, and every key is required
    road = roads.chapter_road_2()
    worse = chapter_car.replace(cornering_stiffness_rear=0.8 * 60000.0,
                                cornering_stiffness_front=1.2 * 60000.0)
    design = steering.lqr_schedule(chapter_car)
    nominal = steering.closed_loop_system(chapter_car, road, design=design)
    built = steering.closed_loop_system(chapter_car, road, plant=worse, design=design)
    assert nominal.params == vehicle_params(chapter_car)
    assert built.params == vehicle_params(worse)
    # the same equations through the same solver: equal whatever the tolerances
    t = np.linspace(0.0, 4.0, 41)
    v = 22.0
    u = np.vstack([np.full(t.size, v), np.full(t.size, 0.004), np.zeros((4, t.size))])
    x0 = [0.1, 0.0, 0.0, 0.5, 0.0, 0.0]
    kw = {"solve_ivp_method": "RK45", "solve_ivp_kwargs": {"rtol": 1e-3, "atol": 1e-6}}
    via_params = ct.input_output_response(nominal, t, u, x0, params=vehicle_params(worse), **kw)
    own = ct.input_output_response(built, t, u, x0, **kw)
    default = ct.input_output_response(nominal, t, u, x0, **kw)
    np.testing.assert_allclose(via_params.states, own.states, rtol=0, atol=1e-12)
    assert np.max(np.abs(np.asarray(via_params.states) - np.asarray(default.states))) > 1e-3
    # the outputs read params too: a_y of the plant, eq. (1.69)
    np.testing.assert_allclose(via_params.outputs["a_y"], own.outputs["a_y"], rtol=0,
                               atol=1e-12)


def test_cached_schedule_and_feedforward_are_fresh_copies(chapter_car):
    a = steering.lqr_schedule(chapter_car)
    a.gains[:] = 0.0
    b = steering.lqr_schedule(chapter_car)
    np.testing.assert_allclose(b.gain(22.0), steering.lqr_gain(chapter_car, 22.0)[0],
                               rtol=1e-12)
    # a different controller model is a different key
    other = chapter_car.replace(mass=1.1 * chapter_car.mass)
    assert not np.allclose(steering.lqr_schedule(other).gain(22.0), b.gain(22.0))
    road = roads.chapter_road_2()
    t = np.linspace(0.0, 5.0, 51)
    ff = steering.feedforward(chapter_car, road, 22.0, t, "inverse")
    ff.delta[:] = 0.0
    again = steering.feedforward(chapter_car, road, 22.0, t, "inverse")
    assert np.max(np.abs(again.delta)) > 0.0


def test_bryson_bounds_are_checked_once_for_the_design_and_the_options():
    from lazyveh_ctrl import FollowOptions
    from lazyveh_ctrl.errors import OptionError

    for make in (lambda b: steering.check_bryson(b), lambda b: FollowOptions(bryson=b)):
        with pytest.raises(OptionError, match="bryson key"):
            make({"e_x": 1.0})
        with pytest.raises(OptionError, match=r"bryson\['e_y'\] must be finite and > 0 m"):
            make({"e_y": -0.1})
        with pytest.raises(TypeError, match="bryson must be a dict"):
            make([("e_y", 0.1)])
    assert steering.check_bryson({"e_y": 0.05})["e_y"] == 0.05


# -- issue 18: the critical speed at the edge ---------------------------------------------------

def test_the_critical_speed_at_the_edge_inverse_system_at_v_c():
    """Issue 18 refused inverse_system at v_c (its DC gain 1/S_kappa is 0 there); issue 20
    item 5 decided from the zeros of a_y/(v_x^2 delta) that the inverse needs no steady
    state: at, next to and above v_c it is the exact inverse, stable, its DC gain
    l (1 + K v_x^2) (0 at v_c). tests/test_above_critical.py checks its poles there."""
    from lazyveh_ctrl.plant import critical_speeds

    demo = Vehicle.from_preset("oversteer-demo")
    v_c = float(critical_speeds(demo.params))
    for v in (v_c, np.nextafter(v_c, 0.0), np.nextafter(v_c, np.inf), 30.0):
        inv = steering.inverse_system(demo, float(v))
        assert np.all(inv.poles().real < 0)
        assert float(ct.dcgain(inv)) == pytest.approx(
            demo.wheelbase * (1 + demo.stability_factor * float(v) ** 2), abs=1e-9)
    # below it, as before: the exact inverse, DC gain 1/S_kappa (two paths)
    inv = steering.inverse_system(demo, 20.0)
    assert float(ct.dcgain(inv)) * float(steady_state_gains(demo, 20.0, "kappa")) == \
        pytest.approx(1.0, rel=1e-12)
