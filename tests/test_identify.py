"""Identification from a drive log (lazyveh_ctrl.identify, issue 22).

The logs are synthetic: the toolbox's own simulation of a car whose
stiffnesses differ from the prior's, with seeded noise; the truth must be
inside the stated intervals, and a log that cannot separate two parameters
must say so.
"""

import json
import math

import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, identify, simulate
from lazyveh_ctrl.cli import main
from lazyveh_ctrl.identify import DriveLogError, IdentificationError, read_log
from lazyveh_ctrl.maneuvers import Maneuver

CHAPTER = Vehicle.from_preset("chapter")
#: The car that "drove" the synthetic logs: not the prior.
TRUE = CHAPTER.replace(cornering_stiffness_front=55000.0, cornering_stiffness_rear=70000.0)


def synthetic_log(car, speeds, *, duration=30.0, dt=0.05, seed=0, r_noise=2e-3,
                  a_y_noise=5e-2, v_y_noise=None, quantum=None, knot=0.5, steer=None,
                  offset=0.0, delay=0.0, lag=0.0):
    """A log of ``car`` on the fast engine: speed blocks, a random sine steer, white noise.

    The steer is piecewise linear on ``knot`` (a multiple of ``dt``), so that the
    log's samples, linear between them, are the input the car saw (no model
    error but the noise, and ``quantum`` [rad] rounding of the logged steer).
    """
    rng = np.random.default_rng(seed)
    tk = np.arange(0.0, duration + knot / 2, knot)
    seg = np.minimum((tk / duration * len(speeds)).astype(int), len(speeds) - 1)
    vk = np.asarray(speeds, dtype=float)[seg]
    dk = (0.03 * np.sin(2 * np.pi * tk / 4.0) + 0.01 * rng.standard_normal(tk.size)
          if steer is None else steer(tk))
    t = np.arange(0.0, duration + dt / 2, dt)
    man = Maneuver(tk, vk, dk)
    if delay:  # the wheels follow the logged steer `delay` (a multiple of dt) late
        man = Maneuver(t, np.interp(t, tk, vk), np.interp(t - delay, tk, dk))
    if lag:  # ... through a first-order lag: solve_ivp's, piece by piece, on a 10x finer grid
        from scipy.integrate import solve_ivp

        fine = np.arange(0.0, duration + dt / 20, dt / 10)
        wheel, x = np.empty(fine.size), [dk[0]]
        for a, b in zip(tk[:-1], tk[1:], strict=True):
            inside = (fine >= a) & (fine < b)
            sol = solve_ivp(lambda s, y: (np.interp(s, tk, dk) - y) / lag, (a, b), x,
                            method="DOP853", rtol=1e-10, atol=1e-13,
                            t_eval=np.r_[fine[inside], b])
            wheel[inside], x = sol.y[0, :-1], sol.y[:, -1]
        wheel[fine >= tk[-1]] = x[0]
        man = Maneuver(fine, np.interp(fine, tk, vk), wheel)
    resp = simulate(car, man, timepts=t, outputs=["r", "a_y", "v_y"])
    d = np.interp(t, tk, dk) + offset
    if quantum is not None:
        d = np.round(d / quantum) * quantum
    cols = {"time [s]": t, "v_x [m/s]": np.interp(t, tk, vk), "delta [rad]": d,
            "r [rad/s]": resp.outputs[0] + r_noise * rng.standard_normal(t.size),
            "a_y [m/s^2]": resp.outputs[1] + a_y_noise * rng.standard_normal(t.size)}
    if v_y_noise is not None:  # a logged side slip (an optical sensor)
        cols["v_y [m/s]"] = resp.outputs[2] + v_y_noise * rng.standard_normal(t.size)
    return cols


def _csv(path, cols):
    from lazyveh_ctrl.cli import _csv_text

    path.write_text(_csv_text({k.split(" [")[0]: (np.asarray(v), k.split(" [")[1][:-1])
                               for k, v in cols.items()}))
    return path


# -- the log format ----------------------------------------------------------------------
def test_maneuver_csv_round_trip_identifies_its_car(capsys, tmp_path):
    """The toolbox's own output reads back and identifies the car that wrote it (1e-6)."""
    path = tmp_path / "ramp.csv"
    assert main(["maneuver", "--name", "chapter-speed-ramp", "--csv", str(path)]) == 0
    capsys.readouterr()
    log = read_log(path)
    assert sorted(log.measured) == ["a_y", "r", "v_y"] and log.delta is not None
    prior = CHAPTER.replace(cornering_stiffness_front=50000.0, cornering_stiffness_rear=75000.0)
    fit = identify.fit_transient(log, prior)
    np.testing.assert_allclose(fit.values, [60000.0, 60000.0], rtol=1e-6)
    assert fit.determined == (True, True) and fit.verdict == "C1 and C2 are determined"


def test_follow_csv_round_trip_identifies_its_car(capsys, tmp_path):
    """``follow --csv`` puts delta, v_x after the outputs, with more columns: read by name."""
    path = tmp_path / "follow.csv"
    assert main(["follow", "--road", "s-curve", "--vx", "20", "--dt", "0.05", "--csv",
                 str(path)]) == 0
    capsys.readouterr()
    assert path.read_text().startswith("time [s],v_y [m/s],r [rad/s],X [m]")
    log = read_log(path)
    assert log.beta is not None and sorted(log.measured) == ["a_y", "r", "v_y"]
    prior = CHAPTER.replace(cornering_stiffness_front=50000.0, cornering_stiffness_rear=75000.0)
    fit = identify.fit_transient(log, prior)
    np.testing.assert_allclose(fit.values, [60000.0, 60000.0], rtol=1e-6)


def _base_log(n=40):
    t = np.arange(n) / 20
    return {"time [s]": t, "v_x [m/s]": np.full(n, 20.0), "delta [rad]": 0.02 * np.sin(t),
            "r [rad/s]": 0.1 * np.sin(t)}


@pytest.mark.parametrize("change, words", [
    (lambda c: c.pop("r [rad/s]"), "no column 'r [rad/s]' (the yaw rate)"),
    (lambda c: c.pop("delta [rad]"), "no column 'delta [rad]'"),
    (lambda c: c.__setitem__("r [deg/s]", c.pop("r [rad/s]")),
     "column r is in [deg/s]; it must be in [rad/s]"),
    (lambda c: c["time [s]"].__setitem__(7, 0.0),
     "column time [s] must be strictly increasing, got 0.3 then 0.0 (row 8)"),
    (lambda c: c["r [rad/s]"].__setitem__(3, np.nan),
     "column r [rad/s] has 1 non-finite value(s), the first nan in row 4"),
    (lambda c: c["v_x [m/s]"].__setitem__(5, 0.0), "column v_x [m/s] must be >= 1 m/s"),
    (lambda c: c.__setitem__("delta [rad]", np.degrees(c["delta [rad]"]) * 3),
     "looks like degrees"),
    (lambda c: [c.__setitem__(k, v[:10]) for k, v in list(c.items())],
     "10 samples, fewer than the 20"),
])
def test_bad_logs_one_line_naming_the_column(tmp_path, change, words):
    cols = _base_log()
    change(cols)
    with pytest.raises(DriveLogError) as info:
        read_log(cols)
    assert words in str(info.value) and "\n" not in str(info.value)
    # the same from a CSV file, the file named
    path = tmp_path / "bad.csv"
    _csv(path, cols)
    with pytest.raises(DriveLogError, match=f"drive log {str(path)!r}"):
        read_log(path)


def test_nan_rows_dropped_with_a_count_and_files_checked(tmp_path, monkeypatch):
    cols = _base_log()
    cols["r [rad/s]"][[3, 9]] = np.nan
    log = read_log(cols, nan="drop")
    assert log.dropped == 2 and log.time.size == 38 and np.all(np.isfinite(log.r))
    bad = tmp_path / "text.csv"
    bad.write_text("time [s],v_x [m/s],delta [rad],r [rad/s]\n0,20,abc,0\n")
    with pytest.raises(DriveLogError, match="not a number"):
        read_log(bad)
    import lazyveh_ctrl.errors as errors

    monkeypatch.setattr(errors, "MAX_FILE_BYTES", 64)
    with pytest.raises(DriveLogError, match="above the limit 64 of a CSV file"):
        read_log(_csv(tmp_path / "big.csv", _base_log()))
    with pytest.raises(DriveLogError, match="is not a regular file"):
        read_log(tmp_path)


# -- steady state (ISO 4138) ----------------------------------------------------------
def _steps(tk):
    """Steer steps held for 3 s, each ramped in 0.5 s: six levels, repeated every 21 s."""
    levels = np.array([0.005, 0.01, 0.02, 0.03, -0.015, 0.025])
    k = (tk // 3.5).astype(int)
    i = k % levels.size
    ramp = np.clip((tk - 3.5 * k) / 0.5, 0, 1)
    return np.where(k > 0, levels[i - 1], 0.0) * (1 - ramp) + levels[i] * ramp


def test_steady_state_recovers_K_offset_and_C2_within_intervals():
    log = read_log(synthetic_log(TRUE, [12, 20, 28], duration=63.0, steer=_steps,
                                 offset=0.002, seed=3, v_y_noise=5e-3))
    fit = identify.fit_steady_state(log, CHAPTER)
    assert fit.names == ("K", "delta_0", "C2")
    for name, truth in (("K", TRUE.stability_factor), ("delta_0", 0.002),
                        ("C2", TRUE.cornering_stiffness_rear)):
        lo, hi = fit.interval(name)
        assert lo <= truth <= hi, (name, truth, lo, hi)
    # the vehicle: C2 from the steady side slip, then K gives C1 (eq. 1.31)
    assert fit.vehicle.stability_factor == pytest.approx(fit["K"], rel=1e-12)
    assert fit.vehicle.cornering_stiffness_front == pytest.approx(55000.0, rel=0.02)
    assert fit.notes["understeer_gradient"] == pytest.approx(fit["K"] * CHAPTER.wheelbase)


def _wheel_log(speeds, ratio=15.0, seed=1, steer=_steps, slow_scale=1.0):
    """A steering-wheel log of steer steps at each speed in turn; the first ``slow_scale`` x."""
    duration = 21.0 * len(speeds)

    def scaled(tk):
        first = tk < duration / len(speeds)
        return steer(tk) * np.where(first, slow_scale, 1.0)

    cols = synthetic_log(TRUE, speeds, duration=duration, steer=scaled, seed=seed)
    cols["steering_wheel_angle [rad]"] = ratio * cols.pop("delta [rad]")
    return read_log(cols)


def _symmetric_steps(tk):
    """:func:`_steps` with left and right turns alike (the offset apart from K and the ratio)."""
    levels = np.array([0.01, -0.01, 0.03, -0.03, 0.02, -0.02])
    k = (tk // 3.5).astype(int)
    i = k % levels.size
    ramp = np.clip((tk - 3.5 * k) / 0.5, 0, 1)
    return np.where(k > 0, levels[i - 1], 0.0) * (1 - ramp) + levels[i] * ramp


def test_steering_ratio_one_speed_is_not_separated_from_K():
    """At one speed r/v_x and v_x r are proportional: the ratio and K correlate > 0.99."""
    fit = identify.fit_steady_state(_wheel_log([19.6, 20.0, 20.4]), CHAPTER)
    k, s = fit.names.index("K"), fit.names.index("steering_ratio")
    assert abs(fit.correlation[k, s]) > 0.99 and fit.ratio_correlation > 0.99
    assert not fit.determined[k] and not fit.determined[s]
    assert "your log is at one speed" in fit.verdict
    # the advice is the closed form's: the slow speed that reaches a correlation of 0.5
    slow = identify.ratio_correlation_bound(fit.prior, 19.6, 30.0)["v_low_goal"]
    assert f"at {slow:.2g} m/s or slower as well as at 30 m/s" in fit.verdict


@pytest.mark.parametrize("v_low", [3.0, 5.0, 10.0])
def test_spread_speeds_reach_the_closed_form_ratio_correlation(v_low):
    """Steady turns at two speeds, the slow ones with the bound's steer: |corr| = 2s/(1+s^2).

    The regression's covariance (the steady fit) against the closed form of
    ratio_correlation_bound; 3 and 30 m/s bring the ratio's correlation with
    K (and the offset) below 0.5, 10 and 30 m/s cannot (0.81 for this car).
    """
    bound = identify.ratio_correlation_bound(TRUE, v_low, 30.0)
    fit = identify.fit_steady_state(_wheel_log([v_low, 30.0], steer=_symmetric_steps,
                                               slow_scale=bound["steer_ratio"]), CHAPTER)
    k, s = fit.names.index("K"), fit.names.index("steering_ratio")
    assert fit.ratio_correlation == pytest.approx(bound["correlation"], abs=0.01)
    assert abs(fit.correlation[k, s]) == pytest.approx(bound["correlation"], abs=0.01)
    for name, truth in (("K", TRUE.stability_factor), ("steering_ratio", 15.0)):
        lo, hi = fit.interval(name)
        assert lo <= truth <= hi, (name, truth, lo, hi)
    if v_low == 3.0:
        assert fit.ratio_correlation < 0.5 and fit.verdict == (
            "K, delta_0, steering_ratio are determined")
    else:
        assert fit.ratio_correlation > 0.5 and "still correlates" in fit.verdict
    # the same speeds with the same steer at both: farther from the bound, never below it
    plain = identify.fit_steady_state(_wheel_log([v_low, 30.0], steer=_symmetric_steps),
                                      CHAPTER)
    assert plain.ratio_correlation > bound["correlation"] + 0.03


def test_straight_driving_has_nothing_to_fit():
    cols = synthetic_log(TRUE, [20], duration=5.0, steer=lambda tk: 0 * tk)
    log = read_log(cols)
    for fit in (identify.fit_steady_state, identify.fit_transient):
        with pytest.raises(IdentificationError, match="nothing to fit: the log is straight"):
            fit(log, CHAPTER)


# -- transient (output error) ---------------------------------------------------------
def test_transient_fit_noise_and_quantisation():
    """10-30 m/s, white noise on r and a_y, 0.1 deg steer quantisation: C1, C2 within 2 %.

    The quantisation is an error in the input, seen through the car: the
    residuals are autocorrelated (lag 1: 0.18 here), and the covariance is
    Newey-West's (over 100 seeded logs in benchmarks/identify.py the 95 %
    intervals then cover C1, C2 in 96 % and 92 %; the white-noise one: 90 %, 88 %).
    """
    log = read_log(synthetic_log(TRUE, [10, 20, 30], duration=60.0, seed=4,
                                 quantum=math.radians(0.1), r_noise=math.radians(0.1)))
    fit = identify.fit_transient(log, CHAPTER)
    np.testing.assert_allclose(fit.values, [55000.0, 70000.0], rtol=0.02)
    assert fit.verdict == "C1 and C2 are determined"
    assert fit.notes["covariance"].startswith("newey-west (residual lag-1 autocorrelation")
    assert np.all((fit.low <= [55000.0, 70000.0]) & ([55000.0, 70000.0] <= fit.high))
    # without the quantisation the errors are the noise's: the truth inside the intervals
    clean = identify.fit_transient(read_log(synthetic_log(TRUE, [10, 20, 30], seed=4)),
                                   CHAPTER)
    assert clean.notes["covariance"] == "white"
    assert np.all((clean.low <= [55000.0, 70000.0]) & ([55000.0, 70000.0] <= clean.high))
    assert clean.notes["noise"]["r"] == pytest.approx(2e-3, rel=0.15)
    assert abs(clean.correlation[0, 1]) < 0.99


def test_finite_differences_match_the_variational_equations():
    log = read_log(synthetic_log(TRUE, [15, 25], duration=6.0, r_noise=0, a_y_noise=0,
                                 knot=1.0, offset=0.001))
    sens = identify.variational_sensitivities(log, CHAPTER, ("C1", "C2", "I_z", "delta_0"))
    var, fd = sens["variational"], sens["finite_difference"]
    assert sens["signals"] == ("r", "a_y")
    scale = np.max(np.abs(var), axis=2, keepdims=True)
    assert np.max(np.abs(fd - var) / scale) < 1e-7


def test_transient_fit_that_does_not_converge_says_so():
    log = read_log(synthetic_log(TRUE, [10, 20, 30], duration=8.0, seed=5))
    with pytest.raises(IdentificationError, match=r"did not converge in 1 evaluations "
                                                  r"\(max_nfev = 1; last cost [0-9.e+]+"):
        identify.fit_transient(log, CHAPTER, max_nfev=1)
    with pytest.raises(IdentificationError, match="fit: 'steering_ratio' needs"):
        identify.fit_transient(log, CHAPTER, fit="C1,steering_ratio")


# -- the vehicle file and the CLI ---------------------------------------------------------
def test_cli_identify_writes_a_vehicle_file_every_command_reads(capsys, tmp_path):
    log = _csv(tmp_path / "drive.csv", synthetic_log(TRUE, [10, 20, 30], seed=6))
    out = tmp_path / "car.toml"
    code = main(["identify", str(log), "--method", "transient", "--out", str(out),
                 "--format", "json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    data = json.loads(captured.out)
    est = data["transient"]["estimates"]
    car = Vehicle.from_toml(out)
    assert car.cornering_stiffness_front == est["C1"]["value"]
    assert car.cornering_stiffness_rear == est["C2"]["value"]
    assert est["C1"]["low"] <= 55000.0 <= est["C1"]["high"]
    text = out.read_text()
    assert "#   C1 = " in text and "# verdict: C1 and C2 are determined" in text
    assert car.mass == CHAPTER.mass and car.name == "chapter-identified"
    code = main(["steady-state", "--vehicle", str(out), "--vx", "20", "--format", "json"])
    assert code == 0 and json.loads(capsys.readouterr().out)["rows"]


def test_cli_identify_bad_input_one_line(capsys, tmp_path):
    path = _csv(tmp_path / "short.csv", {k: v[:10] for k, v in _base_log().items()})
    assert main(["identify", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "fewer than the 20" in err
    path = _csv(tmp_path / "ok.csv", synthetic_log(TRUE, [20], duration=4.0))
    assert main(["identify", str(path), "--qss-fraction", "0"]) == 2
    assert "--qss-fraction must be finite and > 0" in capsys.readouterr().err


# -- the experiment planner -------------------------------------------------------------
def test_planned_intervals_are_the_fits_intervals():
    """The Fisher information at the truth predicts the fit's standard errors (Cramer-Rao)."""
    rng = np.random.default_rng(7)
    tk = np.arange(0.0, 30.25, 0.5)
    vk = np.array([10.0, 20.0, 30.0])[np.minimum((tk / 10).astype(int), 2)]
    dk = 0.03 * np.sin(2 * np.pi * tk / 4.0) + 0.01 * rng.standard_normal(tk.size)
    plan = identify.plan_experiment(TRUE, Maneuver(tk, vk, dk),
                                    noise={"r": 2e-3, "a_y": 5e-2})
    fit = identify.fit_transient(read_log(synthetic_log(TRUE, [10, 20, 30], seed=7)), CHAPTER)
    np.testing.assert_allclose(plan.stderr, fit.stderr, rtol=0.15)
    assert plan.method == "plan" and plan.verdict == "C1 and C2 are determined"


def test_planner_says_which_drive_separates_the_steering_ratio():
    def sine(v, duration, amp=0.03):
        tk = np.arange(0.0, duration + 0.25, 0.5)
        return Maneuver(tk, np.full(tk.size, float(v)), amp * np.sin(2 * np.pi * tk / 4))

    fit = ("C1", "C2", "steering_ratio")
    one = identify.plan_experiment(CHAPTER, [sine(20, 30)], fit=fit)
    three = identify.plan_experiment(CHAPTER, [sine(v, 10) for v in (10, 20, 30)], fit=fit)
    s = fit.index("steering_ratio")
    assert three.stderr[s] < one.stderr[s] / 2
    assert np.max(np.abs(three.correlation[s, :s])) < np.max(np.abs(one.correlation[s, :s]))
    # with C1 and C2 (their combination K) against the ratio: one speed > 0.99; 10-30 m/s
    # no lower than the steady bound; slow tight turns (3 m/s, more of the drive) below 0.5
    bound = identify.ratio_correlation_bound(CHAPTER, 3.0, 30.0)
    assert one.ratio_correlation > 0.99 and "your log is at one speed (v_x 20 m/s)" in one.verdict
    assert three.ratio_correlation > identify.ratio_correlation_bound(CHAPTER, 10.0, 30.0)[
        "correlation"] and "still correlates" in three.verdict
    spread = identify.plan_experiment(
        CHAPTER, [sine(3, 20, amp=0.06 * bound["steer_ratio"]), sine(30, 10)], fit=fit)
    assert bound["correlation"] < spread.ratio_correlation < 0.5
    assert spread.verdict == "C1, C2, steering_ratio are determined"


def test_fit_plot_draws_the_log_the_fit_and_the_residuals():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log = read_log(synthetic_log(TRUE, [10, 20, 30], duration=12.0, seed=8))
    fit = identify.fit_transient(log, CHAPTER)
    res = fit.plot(log)
    try:
        assert len(res.artists["residual"]) == 2  # r and a_y
        for k, name in enumerate(("r", "a_y")):
            resid = res.artists["residual"][k].get_ydata()
            # the residual drawn is the fit's own: its RMS is the one the fit reports
            assert np.sqrt(np.mean(resid**2)) == pytest.approx(fit.residual_rms[name],
                                                               rel=1e-9)
            prior = res.artists["prior"][k].get_ydata()
            assert np.sqrt(np.mean((log.measured[name] - prior) ** 2)) > 1.2 * np.sqrt(
                np.mean(resid**2))  # the prior fits worse
    finally:
        plt.close(res.figure)


def test_transient_fit_of_a_steering_wheel_log_with_its_ratio():
    cols = synthetic_log(TRUE, [10, 20, 30], seed=9)
    cols["steering_wheel_angle [rad]"] = 15.0 * cols.pop("delta [rad]")
    log = read_log(cols)
    with pytest.raises(IdentificationError, match="steering_ratio is needed"):
        identify.fit_transient(log, CHAPTER)
    fit = identify.fit_transient(log, CHAPTER, fit="C1,C2,steering_ratio", steering_ratio=14.0)
    for name, truth in (("C1", 55000.0), ("C2", 70000.0), ("steering_ratio", 15.0)):
        lo, hi = fit.interval(name)
        assert lo <= truth <= hi, (name, truth, lo, hi)
    assert fit.determined == (True, True, True)


def test_transient_fit_of_the_steering_delay(tmp_path):
    """A car whose wheels follow the logged steer 0.1 s late (a multiple of the knots)."""
    log = read_log(synthetic_log(TRUE, [10, 20, 30], seed=10, delay=0.1))
    fit = identify.fit_transient(log, CHAPTER, fit=("C1", "C2", "T_d"))
    for name, truth in (("C1", 55000.0), ("C2", 70000.0), ("T_d", 0.1)):
        lo, hi = fit.interval(name)
        assert lo <= truth <= hi, (name, truth, lo, hi)
    assert fit.vehicle.actuator.T_d == fit["T_d"]
    path = tmp_path / "car.toml"
    path.write_text(identify.vehicle_toml(fit))
    assert Vehicle.from_toml(path) == fit.vehicle  # the [actuator] table reads back


def test_lag_is_exact_at_the_samples_of_a_piecewise_linear_steer():
    """identify.lagged (a recursion, lfilter) against solve_ivp (actuator.command_response)."""
    from lazyveh_ctrl.actuator import Actuator, command_response

    rng = np.random.default_rng(11)
    t = np.arange(0.0, 3.0, 0.05)
    u = np.cumsum(rng.normal(0.0, 0.01, t.size))
    ref = command_response(Actuator(tau_s=0.08), t, u)
    np.testing.assert_allclose(identify.lagged(t, u, 0.08), ref, rtol=0, atol=1e-11)
    odd = np.sort(rng.uniform(0.0, 3.0, 40))  # steps of all lengths: the loop
    np.testing.assert_allclose(identify.lagged(odd, np.interp(odd, t, u), 0.08),
                               command_response(Actuator(tau_s=0.08), odd,
                                                np.interp(odd, t, u)), rtol=0, atol=1e-11)
    assert identify.lagged(t, u, 0.0) is not None and np.array_equal(
        identify.lagged(t, u, 0.0), u)


def test_transient_fit_of_the_steering_lag(tmp_path):
    """Wheels 0.08 s behind the logged steer (a first-order lag): C1, C2, tau_s inside."""
    log = read_log(synthetic_log(TRUE, [10, 20, 30], duration=15.0, seed=12, lag=0.08))
    fit = identify.fit_transient(log, CHAPTER, fit="C1,C2,tau_s")
    for name, truth in (("C1", 55000.0), ("C2", 70000.0), ("tau_s", 0.08)):
        lo, hi = fit.interval(name)
        assert lo <= truth <= hi, (name, truth, lo, hi)
    assert fit.determined == (True, True, True)
    assert fit.vehicle.actuator.tau_s == fit["tau_s"]
    path = tmp_path / "car.toml"
    path.write_text(identify.vehicle_toml(fit))
    assert Vehicle.from_toml(path) == fit.vehicle
    # a car without a lag: the fit starts at the bound 0 (one-sided differences there)
    # and stays within its interval of 0
    none = identify.fit_transient(read_log(synthetic_log(TRUE, [10, 20, 30], duration=15.0,
                                                         seed=12)), CHAPTER, fit="C1,C2,tau_s")
    assert none.interval("tau_s")[0] <= 0.0 <= none.interval("tau_s")[1] + 1e-12
    assert none.verdict == "C1, C2, tau_s are determined" and none.notes["at_bound"] == [
        "tau_s"]


def test_cli_fits_an_estimated_steering_ratio_with_the_stiffnesses(capsys, tmp_path):
    """At one speed the steady ratio is uncertain: fixed, it would bias C1 by 7 %."""
    cols = synthetic_log(TRUE, [19.6, 20.4], duration=42.0, steer=_steps, seed=1, dt=0.1)
    cols["steering_wheel_angle [rad]"] = 15.0 * cols.pop("delta [rad]")
    path = _csv(tmp_path / "wheel.csv", cols)
    assert main(["identify", str(path), "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert not data["steady"]["estimates"]["steering_ratio"]["determined"]
    est = data["transient"]["estimates"]
    for name, truth in (("C1", 55000.0), ("C2", 70000.0), ("steering_ratio", 15.0)):
        assert est[name]["low"] <= truth <= est[name]["high"], name


def test_cli_both_fits_the_steer_offset_the_steady_fit_found(capsys, tmp_path):
    path = _csv(tmp_path / "offset.csv", synthetic_log(TRUE, [12, 28], duration=42.0, dt=0.1,
                                                       steer=_steps, offset=0.002, seed=3))
    assert main(["identify", str(path), "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["steady"]["estimates"]["delta_0"]["low"] > 0
    est = data["transient"]["estimates"]
    for name, truth in (("C1", 55000.0), ("C2", 70000.0), ("delta_0", 0.002)):
        assert est[name]["low"] <= truth <= est[name]["high"], name


def test_cli_plans_a_drive_before_driving_it(capsys, tmp_path):
    """``identify --plan``: the planner's intervals of steer sines at the speeds given."""
    fit = ("C1", "C2", "steering_ratio")
    drive = identify.planned_drive([3.0, 30.0], steer=[math.radians(6.8), math.radians(1.7)],
                                   duration=[20.0, 10.0])
    plan = identify.plan_experiment(CHAPTER, drive, fit=fit)
    assert main(["identify", "--preset", "chapter", "--plan", "3", "30", "--plan-steer",
                 "6.8", "1.7", "--plan-duration", "20", "10", "--fit", ",".join(fit),
                 "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    est = data["identification"]["estimates"]
    np.testing.assert_allclose([est[n]["stderr"] for n in fit], plan.stderr, rtol=1e-12)
    assert data["ratio_correlation"] == pytest.approx(plan.ratio_correlation, rel=1e-12)
    assert [leg["v_x"] for leg in data["plan"]] == [3.0, 30.0]
    # the noise flags: a gyro of 0.2 deg/s and no accelerometer
    quiet = identify.plan_experiment(CHAPTER, drive, fit=fit, noise={"r": math.radians(0.2)})
    assert main(["identify", "--plan", "3", "30", "--plan-steer", "6.8", "1.7",
                 "--plan-duration", "20", "10", "--fit", ",".join(fit), "--plan-noise-r", "0.2",
                 "--plan-noise-a-y", "0", "--format", "json"]) == 0
    est = json.loads(capsys.readouterr().out)["identification"]["estimates"]
    np.testing.assert_allclose([est[n]["stderr"] for n in fit], quiet.stderr, rtol=1e-12)
    assert main(["identify", "--plan", "20", "--plan-duration", "30", "--fit",
                 ",".join(fit)]) == 0
    out = capsys.readouterr().out
    assert "steer sines of 1.7 deg for 30 s at 20 m/s" in out
    assert "your log is at one speed (v_x 20 m/s)" in out
    assert "steering ratio against the stiffness: correlation 0.99" in out
    for argv, words in ((["--plan", "20", "0"], "--plan must be finite and > 0 m/s, got 0.0"),
                        (["--plan", "10", "--plan-steer", "1", "2"],
                         "--plan-steer must be one value or one per speed (1), got 2"),
                        ([str(tmp_path / "x.csv"), "--plan", "10"], "LOG.csv or --plan, not both"),
                        ([], "give LOG.csv (a drive log to fit) or --plan"),
                        (["--plan", "10", "--plan-steer", "-2"],
                         "--plan-steer must be finite and > 0 deg, got -2.0"),
                        (["--plan", "10", "--plan-steer", "100"],
                         "--plan-steer must be at most 1 rad (57.3 deg: a road-wheel steer), "
                         "got 1.74533 rad (100 deg)"),
                        (["--plan", "10", "--plan-noise-r", "0"],
                         "--plan-noise-r must be finite and > 0 deg/s, got 0.0")):
        assert main(["identify", *argv]) == 2
        err = capsys.readouterr().err
        assert words in err and err.count("\n") == 1, err


def test_a_car_nobody_here_wrote_commonroad_with_a_drive_torque():
    """CommonRoad's drift model (BMW 320i set) cruising on its rear-wheel drive torque.

    Its tires' cornering stiffness is proportional to the axle load, which makes
    it neutral at small a_y (K = 0: nothing to compare); the drive torque of a
    resistance of 1 m/s^2 (T_se = 0: rear) gives it a gradient of +0.25 deg/g of
    its own (the drive force along the body against the resistance along the
    velocity). The steady fit's K within 5 % of that slope (measured +1.6 %); the
    transient fit's yaw rate within 10 % RMS of the log's (measured 6 %: that
    force sits at the mass centre, where C1 and C2 cannot put it).
    """
    from reference import commonroad_handling_slope, commonroad_steer_steps
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2

    from lazyveh_ctrl.core.model import GRAVITY

    p = parameters_vehicle2()
    log = read_log(commonroad_steer_steps(p, [20.0], (0.0, 0.5, 1.0, -0.5, -1.0), a_x=1.0,
                                          hold=2.5))
    slope = commonroad_handling_slope(p, 20.0, a_x=1.0)
    loads = p.m * GRAVITY * np.array([p.b, p.a]) / (p.a + p.b)
    prior = Vehicle(p.m, p.a, p.b, p.I_z, -0.8 * p.tire.p_ky1 * loads[0],
                    -1.2 * p.tire.p_ky1 * loads[1], name="guess")
    steady = identify.fit_steady_state(log, prior)
    u = steady.notes["understeer_gradient"]
    assert abs(slope) > 20 * steady.stderr[0] * prior.wheelbase  # clearly non-zero
    assert u == pytest.approx(slope, rel=0.05)
    transient = identify.fit_transient(log, prior)
    assert transient.residual_rms["r"] < 0.1 * np.sqrt(np.mean(log.r**2))
