"""Tests of the fast engine ``lazyveh_ctrl.core.integrate``.

The independent reference is ``reference.piecewise_dop853``: scipy's DOP853
with rtol = atol = 1e-12 on the same piecewise-linear inputs, integrated piece
by piece between the input breakpoints and with ``max_step = 0.05`` s: without
``max_step`` DOP853 itself drifts by ~1.6e-7 m/s in v_y on the speed-ramp
maneuver (measured against rtol = 1e-13), which is larger than the tolerance
checked here.
"""

import warnings

import numpy as np
import pytest
from reference import piecewise_dop853

from lazyveh_ctrl.core.conventions import PATH_OUTPUTS
from lazyveh_ctrl.core.integrate import simulate_path
from lazyveh_ctrl.core.model import state_matrices
from lazyveh_ctrl.errors import (
    ManeuverError,
    OperatingPointError,
    VehicleParameterError,
)
from lazyveh_ctrl.plant import path_outputs

#: Chapter vehicle, Sect. 1.1.1 (m, a1, a2, I_z, C_alpha1, C_alpha2).
CHAPTER = np.array([1000.0, 1.0, 1.5, 1650.0, 60000.0, 60000.0])
RANDOM = CHAPTER * np.random.default_rng(20240531).uniform(0.8, 1.2, (2, 6))
VEHICLES = [CHAPTER, *RANDOM]


def steer_ramp(dt):
    """Maneuver 2: 20 m/s, steer 0 -> 2.7 deg at 1 deg/s from t = 1 s, 35 s."""
    t = np.round(np.arange(0.0, 35.0 + dt / 2, dt), 10)
    return t, np.full(t.size, 20.0), np.deg2rad(np.clip(t - 1.0, 0.0, 2.7))


def speed_ramp(dt):
    """v_x 10 -> 25 -> 10 m/s at 7.5 m/s^2 with 2 deg steer, 35 s."""
    t = np.round(np.arange(0.0, 35.0 + dt / 2, dt), 10)
    v_x = np.interp(t, [0, 5, 7, 20, 22, 35], [10, 10, 25, 25, 10, 10])
    return t, v_x, np.full(t.size, np.deg2rad(2.0))


@pytest.fixture(scope="module")
def dop853_reference():
    """``piecewise_dop853`` of a vehicle and maneuver on a grid, computed once on the finest.

    The 0.1 s grid is every tenth sample of the 0.01 s one, with the same inputs and
    breakpoints: DOP853 takes the same steps (``t_eval`` only samples its dense output),
    so the coarse grid's reference is the fine one's every tenth column (to ~1e-13).
    """
    fine, cache = 0.01, {}

    def reference(params, maneuver, dt, x0):
        key = (params.tobytes(), maneuver.__name__, x0.tobytes())
        t_fine, v_fine, delta_fine = maneuver(fine)
        if key not in cache:
            cache[key] = piecewise_dop853(params, t_fine, v_fine, delta_fine, x0)
        step = round(dt / fine)
        t, v_x, delta = maneuver(dt)
        for fine_signal, signal in ((t_fine, t), (v_fine, v_x), (delta_fine, delta)):
            np.testing.assert_array_equal(fine_signal[::step], signal)
        return cache[key][:, ::step]

    return reference


@pytest.mark.parametrize("params", VEHICLES, ids=["chapter", "random0", "random1"])
@pytest.mark.parametrize("maneuver", [steer_ramp, speed_ramp])
@pytest.mark.parametrize("dt", [0.01, 0.1])
def test_matches_dop853(params, maneuver, dt, dop853_reference):
    t, v_x, delta = maneuver(dt)
    x0 = np.array([0.0, 0.0, 1.0, -2.0, 0.3])
    got = simulate_path(params, t, v_x, delta, x0)[0]
    ref = dop853_reference(params, maneuver, dt, x0)
    err = np.abs(got - ref).max(axis=1)
    assert err[[0, 1]].max() <= 1e-8
    assert err[[2, 3]].max() <= 1e-7
    assert err[4] <= 1e-8
    if maneuver is speed_ramp:
        # a varying speed: X, Y by the order-6 quadrature, no substeps where the speed is
        # held (seen 4e-12 to 1.5e-11 m; the order-4 one with the stiffness substeps 2e-10
        # to 7e-9 m); v_y, r, psi as before (the Magnus steps where it changes keep theirs)
        assert err[[2, 3]].max() <= 5e-11
        assert err[[0, 1, 4]].max() <= 1e-11


@pytest.mark.parametrize("maneuver", [steer_ramp, speed_ramp])
def test_straight_driving(maneuver):
    t, v_x, _ = maneuver(0.05)
    x = simulate_path(CHAPTER, t, v_x, np.zeros(t.size), np.zeros(5))[0]
    # exact integral of the piecewise-linear speed
    distance = np.r_[0.0, np.cumsum(0.5 * np.diff(t) * (v_x[1:] + v_x[:-1]))]
    np.testing.assert_allclose(x[2], distance, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(x[[0, 1, 3, 4]], 0.0)


@pytest.mark.parametrize("params", VEHICLES, ids=["chapter", "random0", "random1"])
def test_steady_state_circle(params):
    v_x, delta = 20.0, np.deg2rad(2.0)
    a, b = state_matrices(params, v_x)
    vy, r = -np.linalg.solve(a, b * delta)
    t = np.linspace(0.0, 20.0, 2001)
    x = simulate_path(params, t, np.full(t.size, v_x), np.full(t.size, delta),
                      [vy, r, 0.0, 0.0, 0.0])[0]
    np.testing.assert_allclose(x[0], vy, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(x[1], r, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(x[4], r * t, rtol=1e-10, atol=1e-12)
    # exact centre: the point 1/r to the left of the velocity (v_x, v_y)
    centre = np.array([-vy, v_x]) / r
    radius = np.hypot(x[2] - centre[0], x[3] - centre[1])
    np.testing.assert_allclose(radius, np.hypot(v_x, vy) / abs(r), rtol=0, atol=1e-8)
    # the chapter's R = 1/kappa = v_x/r is the same circle up to O(beta^2)
    out = outputs_from_states(params, v_x, delta, x)
    beta = vy / v_x
    np.testing.assert_allclose(radius, 1.0 / out["kappa"], rtol=beta**2)
    np.testing.assert_allclose(out["X_0"], centre[0], atol=abs(v_x / r) * beta**2)
    np.testing.assert_allclose(out["Y_0"], centre[1], atol=abs(v_x / r) * beta**2)


def test_mirror_symmetry():
    t, v_x, delta = speed_ramp(0.1)
    left = simulate_path(CHAPTER, t, v_x, delta, np.zeros(5))[0]
    right = simulate_path(CHAPTER, t, v_x, -delta, np.zeros(5))[0]
    np.testing.assert_allclose(right[[0, 1, 3, 4]], -left[[0, 1, 3, 4]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(right[2], left[2], rtol=0, atol=1e-9)


@pytest.mark.parametrize("n_batch", [3, 40])  # 40 takes the time-loop recursion
def test_batch_equals_per_trace(n_batch):
    rng = np.random.default_rng(7)
    params = CHAPTER * rng.uniform(0.8, 1.2, (n_batch, 6))
    t, v_x, delta = speed_ramp(0.1)
    x0 = rng.normal(0.0, 0.1, (n_batch, 5))
    # the default substeps follow the stiffest vehicle: fix them to compare exactly
    batch = simulate_path(params, t, v_x, delta, x0, substeps=10)
    assert batch.shape == (n_batch, 5, t.size)
    for i in (0, n_batch - 1):
        single = simulate_path(params[i], t, v_x, delta, x0[i], substeps=10)[0]
        np.testing.assert_allclose(batch[i], single, rtol=1e-12, atol=1e-10)
    # batched inputs and one vehicle
    scale = np.linspace(0.5, 1.5, n_batch)[:, None]
    rows = simulate_path(CHAPTER, t, v_x * scale, delta * scale, np.zeros(5), substeps=10)
    single = simulate_path(CHAPTER, t, v_x * scale[-1], delta * scale[-1], np.zeros(5),
                           substeps=10)[0]
    np.testing.assert_allclose(rows[-1], single, rtol=1e-12, atol=1e-10)


def test_substeps_consistent():
    t, v_x, delta = steer_ramp(0.1)
    coarse = simulate_path(CHAPTER, t, v_x, delta, np.zeros(5), substeps=10)
    fine = simulate_path(CHAPTER, t, v_x, delta, np.zeros(5), substeps=20)
    np.testing.assert_allclose(coarse, fine, rtol=0, atol=1e-8)


def outputs_from_states(params, v_x, delta, states):
    return dict(zip(PATH_OUTPUTS, path_outputs(params, v_x, delta, states), strict=True))


def test_outputs_from_states():
    t = np.linspace(0.0, 2.0, 21)
    delta = np.where(t > 1.0, 0.02, 0.0)
    x = simulate_path(CHAPTER, t, np.full(t.size, 20.0), delta, np.zeros(5))[0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = outputs_from_states(CHAPTER, 20.0, delta, x)
    straight = t <= 1.0
    for name in ("x_0", "y_0", "X_0", "Y_0"):
        assert np.all(out[name][straight] == np.inf)
        assert np.all(np.isfinite(out[name][~straight]))
    np.testing.assert_array_equal(out["beta"], x[0] / 20.0)
    np.testing.assert_array_equal(out["kappa"], x[1] / 20.0)


@pytest.mark.parametrize(
    ("change", "error", "match"),
    [
        ({"timepts": [0.0, 1.0, 1.0]}, ManeuverError, "strictly increasing"),
        ({"timepts": [0.0, 1.0, np.nan]}, ManeuverError, "timepts must be finite"),
        ({"v_x": [20.0, 0.0, 20.0]}, OperatingPointError, "v_x must be finite and > 0 m/s"),
        ({"v_x": [20.0, np.inf, 20.0]}, ManeuverError, "v_x must be finite"),
        ({"delta": [0.0, np.nan, 0.0]}, ManeuverError, "delta must be finite"),
        ({"delta": [0.0, 0.0]}, ManeuverError, r"delta must have shape \(3,\)"),
        ({"x0": np.zeros(4)}, ManeuverError, r"x0 must have shape \(5,\)"),
        ({"params": -CHAPTER}, VehicleParameterError, "mass"),
        ({"params": np.tile(CHAPTER, (2, 1)), "x0": np.zeros((3, 5))}, ManeuverError,
         "share n_batch"),
    ],
)
def test_bad_inputs_raise(change, error, match):
    args = {"params": CHAPTER, "timepts": [0.0, 1.0, 2.0], "v_x": [20.0, 20.0, 20.0],
            "delta": [0.0, 0.01, 0.0], "x0": np.zeros(5)} | change
    with pytest.raises(error, match=match):
        simulate_path(**args)
    assert issubclass(error, ValueError)


def test_bad_substeps():
    args = (CHAPTER, [0.0, 1.0], [20.0, 20.0], [0.0, 0.0], np.zeros(5))
    with pytest.raises(ManeuverError, match="substeps"):
        simulate_path(*args, substeps=0)
    with pytest.raises(TypeError, match="substeps"):
        simulate_path(*args, substeps=2.5)


def test_scan_batch_equals_steps_and_per_trace():
    """The blocked scan (constant v_x, uniform grid) against the step recursion and DOP853.

    A uniform grid at constant speed takes the scan; the same grid with half a step more at
    its end is not uniform and takes the step recursion, with the same internal steps up
    to the common end. Both are the exact first-order hold of the same piecewise-linear
    input, so they must agree to round-off at the common samples. The speeds per vehicle span
    oscillatory, overdamped and (for the chapter vehicle at its critical damping speed)
    repeated-eigenvalue modes.
    """
    rng = np.random.default_rng(11)
    n = 48
    params = CHAPTER * rng.uniform(0.8, 1.2, (n, 6))
    params[0] = CHAPTER
    # chapter vehicle: (tr A / 2)^2 = det A at v^2 = ((k / 2)^2 - c) / d with
    # tr A = -k / v and det A = c / v^2 + d
    a_1, a_2 = state_matrices(CHAPTER, 1.0)[0], state_matrices(CHAPTER, 2.0)[0]
    k = -np.trace(a_1)
    d = (4.0 * np.linalg.det(a_2) - np.linalg.det(a_1)) / 3.0
    c = np.linalg.det(a_1) - d
    v_double = np.sqrt((k**2 / 4.0 - c) / d)
    a_double = state_matrices(CHAPTER, v_double)[0]
    assert np.trace(a_double) ** 2 / 4.0 - np.linalg.det(a_double) == pytest.approx(0.0, abs=1e-9)
    speeds = np.r_[v_double, rng.uniform(4.0, 35.0, n - 1)]
    t, _, delta = steer_ramp(0.01)
    v_x = np.repeat(speeds[:, None], t.size, axis=1)
    x0 = rng.normal(0.0, 0.05, (n, 5))
    scan = simulate_path(params, t, v_x, delta, x0, substeps=2)
    singles = [simulate_path(params[i], t, v_x[i], delta, x0[i], substeps=2)[0]
               for i in (0, 1, n - 1)]
    # the step recursion: a non-uniform grid holding the same input (constant at the end)
    t_steps = np.append(t, t[-1] + 0.5 * (t[-1] - t[-2]))
    steps = simulate_path(params, t_steps, np.c_[v_x, v_x[:, -1]], np.append(delta, delta[-1]),
                          x0, substeps=2)[:, :, :-1]
    # X, Y [m]: the two quadratures round differently over ~700 m (seen: 2e-10 m)
    scale = np.array([1.0, 1.0, 10.0, 10.0, 1.0])[:, None]
    np.testing.assert_array_less(np.abs(scan - steps) / scale, 1e-10)
    for i, single in zip((0, 1, n - 1), singles, strict=True):
        np.testing.assert_array_less(np.abs(scan[i] - single) / scale, 1e-10)
    for i in (0, n - 1):
        err = np.abs(scan[i] - piecewise_dop853(params[i], t, v_x[i], delta, x0[i])).max(axis=1)
        assert err[[0, 1, 4]].max() <= 1e-9
        assert err[[2, 3]].max() <= 1e-8
    # one vehicle, shared inputs, batched initial states; batched steer inputs
    rows = simulate_path(CHAPTER, t, v_x[1], delta, x0, substeps=2)
    np.testing.assert_array_less(np.abs(rows[-1] - simulate_path(
        CHAPTER, t, v_x[1], delta, x0[-1], substeps=2)[0]) / scale, 1e-10)
    steer = delta * np.linspace(-1.0, 1.0, n)[:, None]
    rows = simulate_path(params, t, v_x, steer, x0, substeps=2)
    np.testing.assert_array_less(np.abs(rows[-1] - simulate_path(
        params[-1], t, v_x[-1], steer[-1], x0[-1], substeps=2)[0]) / scale, 1e-10)


def test_stiff_steps_stay_exact():
    """At 3 m/s a 1 s step amplifies rounding far beyond what a blocked scan may: exact still."""
    t = np.linspace(0.0, 10.0, 11)
    v_x, delta = np.full(t.size, 3.0), np.deg2rad(np.clip(t - 1.0, 0.0, 2.0))
    got = simulate_path(CHAPTER, t, v_x, delta, np.zeros(5), substeps=1)[0]
    ref = piecewise_dop853(CHAPTER, t, v_x, delta, np.zeros(5))
    np.testing.assert_allclose(got[[0, 1, 4]], ref[[0, 1, 4]], rtol=0, atol=1e-9)


def test_step_keys_and_reused_scratch_memory():
    """Issue 19 overheads: the step-map keys are np.unique's; pooled scratch never leaks out."""
    from lazyveh_ctrl.core.integrate import _unique_rows

    rng = np.random.default_rng(19)
    keys = np.column_stack([rng.choice([20.0, 21.5, 23.0], 300), rng.choice([20.0, 22.0], 300),
                            rng.choice([1e11, 2e11], 300)])
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    got_first, got_key = _unique_rows(keys)
    np.testing.assert_array_equal(got_first, first)
    np.testing.assert_array_equal(got_key, inverse.ravel())
    # a result made with pooled workspaces stays as it was after the next runs reuse them
    t = np.linspace(0.0, 5.0, 501)
    delta = np.deg2rad(np.clip(t - 1.0, 0.0, 1.0))
    first_run = simulate_path(CHAPTER, t, np.full(t.size, 20.0), delta, np.zeros(5))
    kept = first_run.copy()
    other = simulate_path(CHAPTER, t, np.full(t.size, 25.0), -delta, np.zeros(5))
    again = simulate_path(CHAPTER, t, np.full(t.size, 20.0), delta, np.zeros(5))
    np.testing.assert_array_equal(first_run, kept)
    np.testing.assert_array_equal(again, kept)
    assert not np.array_equal(other, kept)
    ref = piecewise_dop853(CHAPTER, t, np.full(t.size, 20.0), delta, np.zeros(5))
    np.testing.assert_allclose(kept[0, [0, 1, 4]], ref[[0, 1, 4]], rtol=0, atol=1e-9)


def test_few_traces_run_one_by_one_as_alone_and_match_the_scan():
    """Issue 19 item 4: up to eight constant-speed traces take the banded recursion one by
    one (each bit for bit as alone, at its own speed); a ninth sends the batch to the
    blocked scan, which agrees to round-off; the trace against DOP853; the outputs written
    in place (``out=``) are the allocating kernels' bit for bit."""
    from lazyveh_ctrl.core import integrate, kinematics

    rng = np.random.default_rng(41)
    t, _, delta = steer_ramp(0.01)
    params = CHAPTER * rng.uniform(0.8, 1.2, (9, 6))
    v_x = np.repeat(rng.uniform(8.0, 30.0, (9, 1)), t.size, axis=1)
    x0 = rng.normal(0.0, 0.05, (9, 5))
    few = simulate_path(params[:3], t, v_x[:3], delta, x0[:3])
    for i in range(3):
        np.testing.assert_array_equal(few[i], simulate_path(params[i], t, v_x[i], delta, x0[i])[0])
    assert integrate._ONE_BY_ONE < 9
    scan = simulate_path(params, t, v_x, delta, x0)
    scale = np.array([1.0, 1.0, 10.0, 10.0, 1.0])[:, None]
    np.testing.assert_array_less(np.abs(scan[:3] - few) / scale, 1e-10)
    assert not np.array_equal(scan[:3], few)  # two different recursions
    err = np.abs(few[0] - piecewise_dop853(params[0], t, v_x[0], delta, x0[0])).max(axis=1)
    assert err[[0, 1, 4]].max() <= 1e-9 and err[[2, 3]].max() <= 1e-8
    beta, kappa, psi = rng.normal(size=(3, 50))
    kappa[::7] = 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        ref = kinematics.body_icr(beta, kappa)
        got = kinematics.body_icr(beta, kappa, out=(np.empty(50), np.empty(50)))
    np.testing.assert_array_equal(got, ref)
    xy = rng.normal(size=(2, 50))
    ref = kinematics.global_icr(beta, psi, kappa, *xy)
    got = kinematics.global_icr(beta, psi, kappa, *xy, out=(np.empty(50), np.empty(50)))
    np.testing.assert_array_equal(got, ref)


# -- issue 19 item 2: the varying-speed step maps and the batch recursion ------------------

def test_lpv_maps_componentwise_equal_the_5x5_magnus_maps():
    """The componentwise sixth-order Magnus maps (the fast engine's at a varying speed) against
    the same scheme on 5x5 generators and scipy's expm of their Magnus generator: random cars,
    speeds from 3 to 40 m/s ramping both ways and steps up to 0.05 s, which puts a few steps past
    the Taylor path's norm bound (those go to expm there too)."""
    from scipy.linalg import expm

    from lazyveh_ctrl.core import integrate

    rng = np.random.default_rng(192)
    n = 80
    params = CHAPTER * rng.uniform(0.7, 1.3, (n, 6))
    va = rng.uniform(3.0, 40.0, n)
    vb = np.clip(va + rng.uniform(-2.0, 2.0, n), 3.0, None)
    vb[:20] = va[:20]  # constant-speed steps take the same code
    h = rng.uniform(0.001, 0.05, n)
    got = np.empty((n, 3, 5, 1))
    for i in range(n):  # one map at a time: a vehicle alone and in a batch see the same ops
        integrate._lpv_table(params[i:i + 1], va[i], vb[i], h[i], got[i:i + 1])
    batch = np.empty((1, 3, 5, n))  # the cars side by side, each with its own step
    integrate._lpv_table(params, va[None], vb[None], h[None], batch)
    np.testing.assert_array_equal(batch[0].transpose(2, 0, 1), got[..., 0])
    ref = integrate._step_maps(params, va, vb, h)[:, :3]
    stiff = np.abs(ref[:, :2, :2]).sum(axis=2).max(axis=1) > 1.5
    assert 10 <= stiff.sum() <= 40
    np.testing.assert_allclose(got[..., 0], ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    # constant speed: the exact first-order hold, expm of h L(v_x)
    gen = integrate._generator(params[:20], va[:20]) * h[:20, None, None]
    np.testing.assert_allclose(got[:20, ..., 0], expm(gen)[:, :3], rtol=0, atol=1e-13)


def test_speed_ramp_batch_is_each_car_alone_and_matches_dop853(monkeypatch):
    """Both many-trace recursions (the banded solve of all traces at once, and the loop over
    time with the maps made per block of steps) give each car the same numbers in batches of
    different sizes, bit for bit, with a shared and with per-car speed rows; they agree to
    1e-10 with each other and with the one-by-one path of a car alone; DOP853 at 1e-12 as
    before (1e-12 m/s, 3e-9 m: the quadrature of X, Y on this steer ramp)."""
    from lazyveh_ctrl.core import integrate

    monkeypatch.setattr(integrate, "_CPUS", 1)  # one chunk
    banded = integrate._FEW_TRACES
    rng = np.random.default_rng(1902)
    n = 40
    params = CHAPTER * rng.uniform(0.8, 1.2, (n, 6))
    t, v_x, delta = speed_ramp(0.1)
    t, v_x, delta = t[:81], v_x[:81], delta[:81] * np.linspace(0.5, 1.5, 81)  # 8 s
    x0 = rng.normal(0.0, 0.05, (n, 5))
    rows = np.repeat(v_x[None], n, axis=0)
    rows[::2] *= 1.1  # per-car speed rows: every step's map is its own
    scale = np.array([1.0, 1.0, 10.0, 10.0, 1.0])[:, None]
    for speed in (v_x, rows):
        runs = []
        for few in (banded, 32):  # the banded solve, then the loop (>= 32)
            monkeypatch.setattr(integrate, "_FEW_TRACES", few)
            whole = simulate_path(params, t, speed, delta, x0, substeps=10)
            part = simulate_path(params[5:38], t, speed[5:38] if speed.ndim > 1 else speed,
                                 delta, x0[5:38], substeps=10)
            np.testing.assert_array_equal(part, whole[5:38])
            runs.append(whole)
        np.testing.assert_array_less(np.abs(runs[0] - runs[1]) / scale[None], 1e-10)
        assert not np.array_equal(runs[0], runs[1])  # two different recursions
        i = 0 if speed.ndim > 1 else n - 1
        row = speed[i] if speed.ndim > 1 else speed
        alone = simulate_path(params[i], t, row, delta, x0[i], substeps=10)[0]
        np.testing.assert_array_less(np.abs(whole[i] - alone) / scale, 1e-10)
        err = np.abs(whole[i] - piecewise_dop853(params[i], t, row, delta, x0[i])).max(axis=1)
        # X, Y: 1e-8 m with the order-4 quadrature, seen 3e-13 m with the order-6 one
        assert err[[0, 1, 4]].max() <= 1e-10 and err[[2, 3]].max() <= 5e-12


def test_few_traces_at_a_varying_speed_run_as_alone_on_any_grid():
    """Up to eight traces at a varying speed run one by one (each bit for bit as alone); on a
    non-uniform grid (the telescoped quadrature with its steps' weights) and on a uniform one
    the trace is DOP853's at 1e-12."""
    rng = np.random.default_rng(1903)
    params = CHAPTER * rng.uniform(0.8, 1.2, (3, 6))
    t, v_x, delta = speed_ramp(0.05)
    t, v_x, delta = t[80:201] - 4.0, v_x[80:201], delta[80:201] * np.linspace(0.2, 1.8, 121)
    x0 = rng.normal(0.0, 0.05, (3, 5))
    rows = v_x * np.array([[0.9], [1.0], [1.2]])
    few = simulate_path(params, t, rows, delta, x0, substeps=2)  # the batch's substeps
    for i in range(3):
        alone = simulate_path(params[i], t, rows[i], delta, x0[i], substeps=2)[0]
        np.testing.assert_array_equal(few[i], alone)
    odd = np.sort(np.r_[t, rng.uniform(0.0, 6.0, 30)])  # steps of all lengths
    for grid in (t, odd):
        v_g, d_g = np.interp(grid, t, rows[2]), np.interp(grid, t, delta)
        got = simulate_path(params[2], grid, v_g, d_g, x0[2])[0]
        err = np.abs(got - piecewise_dop853(params[2], grid, v_g, d_g, x0[2])).max(axis=1)
        # X, Y: 1e-8 m with the order-4 quadrature, seen 2.3e-13 m with the order-6 one
        assert err[[0, 1, 4]].max() <= 1e-10 and err[[2, 3]].max() <= 5e-12


def test_input_kinks_ignore_the_rounding_of_a_slow_ramp_and_keep_a_real_kink():
    """A 0.042 rad ramp over 142.6 s on a 0.01 s grid has no kink but its ends.

    Rounding of its samples moves the slope by about eps |y| / dt, which
    passed the old 1e-12-of-the-largest-slope bound at every sample; a slope
    change of 1e-6 of the slope is still a kink.
    """
    from lazyveh_ctrl.core.integrate import input_kinks

    t = np.linspace(0.0, 142.6, 14261)
    ramp = np.interp(t, [0.0, 142.6], [0.0, 0.042])
    assert input_kinks(t, ramp).tolist() == [0, t.size - 1]
    bent = np.interp(t, [0.0, 71.3, 142.6], [0.0, 0.021, 0.042 * (1 + 1e-6)])
    assert input_kinks(t, bent).tolist() == [0, 7130, t.size - 1]


def test_banded_recursion_of_exactly_eight_traces_on_a_long_grid_is_each_alone():
    """8 traces, 6000 steps at a varying speed: each trace bit for bit as alone.

    numpy 2.4.6's ``np.negative(x.T, out=strided)`` wrote wrong values for an
    input of 8 columns and >~ 5000 rows (n = 1..64: only 8), which made the
    banded solve of a chunk of 8 cars wrong (96 m in Y after 60 s: 16 cars on
    2 CPUs); checked against DOP853 too.
    """
    from lazyveh_ctrl.core import integrate

    t = np.linspace(0.0, 60.0, 6001)
    v_x = np.interp(t, [0.0, 20.0, 20.5, 40.0, 40.5, 60.0], [10, 10, 20, 20, 30, 30])
    delta = 0.03 * np.sin(2 * np.pi * t / 4.0)
    params = np.tile([1000.0, 1.0, 1.5, 1650.0, 6e4, 6e4], (8, 1))
    params[:, 4] *= 1 + 1e-3 * np.arange(8)
    h = np.diff(t)
    dest = tuple(np.empty((8, t.size)) for _ in range(3))
    integrate._recursion_banded(params, v_x[None], np.zeros((3, 8)), delta[:, None], h, dest)
    for i in (0, 7):
        alone = tuple(np.empty((1, t.size)) for _ in range(3))
        integrate._recursion_banded(params[i:i + 1], v_x[None], np.zeros((3, 1)),
                                    delta[:, None], h, alone)
        for got, ref in zip(dest, alone, strict=True):
            np.testing.assert_array_equal(got[i], ref[0])


# -- issue 19 row 6: the varying-speed path on the compiled kernel (kernel="numba") -----------

def test_numba_kernel_agrees_with_numpy_and_gives_each_car_as_alone():
    """kernel='numba' (core/integrate_numba.py) against the numpy kernel, the reference, to
    1e-12 of each state's scale: shared and per-car speed rows, a varying steer, a grid of
    odd steps with substeps; each car bit for bit in a part of the batch and alone; a car with
    a step too stiff for the Taylor series is the numpy kernel's car alone, bit for bit; a
    constant speed is the numpy kernel's run (one path); a bad kernel is refused."""
    from lazyveh_ctrl.errors import OptionError

    rng = np.random.default_rng(1904)
    n = 10
    params = CHAPTER * rng.uniform(0.8, 1.2, (n, 6))
    t, v_x, delta = speed_ramp(0.02)
    t, v_x = t[200:501] - 4.0, v_x[200:501]  # 1 s at 10 m/s, the ramp to 25, 3 s held
    delta = delta[200:501] * np.linspace(0.2, 1.8, t.size)
    x0 = rng.normal(0.0, 0.05, (n, 5))
    rows = v_x * rng.uniform(0.9, 1.2, (n, 1))

    def close(got, ref):
        np.testing.assert_array_less(np.abs(got - ref).max(axis=(0, 2)),
                                     1e-12 * np.abs(ref).max(axis=(0, 2)))
        assert not np.array_equal(got, ref)  # two kernels

    for speed in (v_x, rows):
        ref = simulate_path(params, t, speed, delta, x0, substeps=2)
        got = simulate_path(params, t, speed, delta, x0, substeps=2, kernel="numba")
        close(got, ref)
        part = simulate_path(params[3:9], t, speed if speed.ndim == 1 else speed[3:9], delta,
                             x0[3:9], substeps=2, kernel="numba")
        np.testing.assert_array_equal(part, got[3:9])
    alone = simulate_path(params[5], t, v_x, delta, x0[5], substeps=2, kernel="numba")
    shared = simulate_path(params, t, v_x, delta, x0, substeps=2, kernel="numba")
    np.testing.assert_array_equal(alone[0], shared[5])
    odd = np.sort(np.r_[t[::5], rng.uniform(0.0, 6.0, 30)])
    v_o, d_o = np.interp(odd, t, v_x), np.interp(odd, t, delta)
    close(simulate_path(params, odd, v_o, d_o, x0, kernel="numba"),
          simulate_path(params, odd, v_o, d_o, x0))
    # a car 20x stiffer: its steps of 0.02 s are past the Taylor series' norm bound
    stiff = params.copy()
    stiff[4, [0, 3]] *= 0.05
    got = simulate_path(stiff, t, v_x, delta, x0, substeps=1, kernel="numba")
    for i in (4, 6):
        np.testing.assert_array_equal(
            got[i], simulate_path(stiff[i], t, v_x, delta, x0[i], substeps=1)[0] if i == 4 else
            simulate_path(stiff[i], t, v_x, delta, x0[i], substeps=1, kernel="numba")[0])
    assert np.abs(got[4, 1]).max() > 0.0
    held = np.full(t.size, 20.0)
    np.testing.assert_array_equal(simulate_path(params, t, held, delta, x0, kernel="numba"),
                                  simulate_path(params, t, held, delta, x0))
    with pytest.raises(OptionError, match="^kernel must be one of 'numpy', 'numba'; got 'cuda'"):
        simulate_path(params, t, v_x, delta, x0, kernel="cuda")


def test_simulate_takes_the_kernel_of_its_fast_engine_only():
    """simulate(kernel='numba') on the chapter speed ramp: every output within 1e-12 of its
    scale of the numpy kernel's, for a car alone and a small batch; another engine and a
    saturating tire refuse the kernel, naming it and the engine."""
    from lazyveh_ctrl import Vehicle, maneuvers, simulate
    from lazyveh_ctrl.errors import OptionError
    from lazyveh_ctrl.tires import Tire

    car = Vehicle.from_preset("chapter")
    ramp = maneuvers.chapter_speed_ramp(car)
    cars = [car, car.replace(mass=1100.0), car.replace(yaw_inertia=1500.0)]
    for who in (car, cars):
        ref, got = simulate(who, ramp), simulate(who, ramp, kernel="numba")
        assert got.title == "simulate (fast, numba)" and ref.title == "simulate (fast)"
        for name in ref.output_labels:
            scale = np.abs(ref.outputs[name]).max()
            np.testing.assert_array_less(np.abs(got.outputs[name] - ref.outputs[name]),
                                         1e-12 * scale + 1e-300, err_msg=name)
    with pytest.raises(OptionError, match=r"^kernel='numba' is a kernel of engine 'fast' \(the "
                                          r"linear tire's\); got engine 'scipy'$"):
        simulate(car, ramp, engine="scipy", kernel="numba")
    with pytest.raises(OptionError, match="the vehicle's tire is fiala$"):
        simulate(car.replace(tire=Tire("fiala", mu=0.9)), ramp, kernel="numba")


def test_varying_speed_keeps_the_magnus_steps_and_refines_only_where_the_speed_changes():
    """3 -> 6 m/s, held, -> 4 m/s under a steer sine (h rho / v up to 0.8 at 0.01 s): against
    DOP853, v_y, r and psi as accurate as with the constant-speed step rule everywhere
    (seen 2.2e-12, 1.4e-14: the same steps where the speed changes); with the twice larger
    bound of the held stretch everywhere they were 9.7e-12 and 2.0e-13, and X, Y with the
    order-4 quadrature 1e-9 m (now 1.9e-12 m). The default grid is coarser than the
    constant-speed rule's only on the held stretch."""
    from lazyveh_ctrl.core import integrate

    t = np.round(np.arange(0.0, 4.0001, 0.01), 10)
    v_x = np.interp(t, [0.0, 1.5, 2.5, 4.0], [3.0, 6.0, 6.0, 4.0])
    delta = 0.05 * np.sin(2 * np.pi * t / 1.5)
    got = simulate_path(CHAPTER, t, v_x, delta, np.zeros(5))[0]
    err = np.abs(got - piecewise_dop853(CHAPTER, t, v_x, delta, np.zeros(5))).max(axis=1)
    assert err[[0, 1]].max() <= 4e-12 and err[4] <= 5e-14 and err[[2, 3]].max() <= 1e-11
    fine = integrate._substeps(CHAPTER[None], t, v_x[None], None, integrate.MAX_STIFF_STEP)
    steps = integrate._substeps(CHAPTER[None], t, v_x[None], None,
                                integrate._stiff_bounds(v_x[None]))
    held = np.diff(v_x) == 0.0
    np.testing.assert_array_equal(steps[~held], fine[~held])
    assert np.all(steps[held] < fine[held])
