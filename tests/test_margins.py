"""Margins of the steering loop broken at the steer (issue 20, item 4)."""

import json

import control as ct
import matplotlib.pyplot as plt
import numpy as np
import pytest
from scipy.linalg import expm

from lazyveh_ctrl import Vehicle, steering
from lazyveh_ctrl.actuator import Actuator
from lazyveh_ctrl.cli import main
from lazyveh_ctrl.margins import loop_gain, loop_margins
from lazyveh_ctrl.plotting.margins import plot_margins

CAR = Vehicle.from_preset("chapter")
LAZY = Actuator(T_d=0.2, tau_s=0.1)


def delayed_loop(a, b_now, b_late, f, delay, x0, t_end, n=10):
    r"""``x' = A x + b_now u(t) + b_late u(t - delay)``, ``u = -f x``, by exact steps.

    The command is held linearly between samples ``h = delay / n`` (zero before
    the start); each step is the exact first-order-hold map of the augmented
    exponential, the delayed command read ``n`` samples back, ``u_{k+1}``
    solved for with ``x_{k+1}``. Returns the times and the states.
    """
    k = a.shape[0]
    h = delay / n
    gen = np.zeros((k + 4, k + 4))
    gen[:k, :k], gen[:k, k], gen[:k, k + 1] = a, b_now, b_late
    gen[k:k + 2, k + 2:] = np.eye(2)
    m = expm(gen * h)
    phi, g0, g1 = m[:k, :k], m[:k, k:k + 2], m[:k, k + 2:] / h
    lhs = np.linalg.inv(np.eye(k) + np.outer(g1[:, 0], f))
    x = np.asarray(x0, dtype=float)
    us = [0.0] * n + [float(-f @ x)]
    out = [x]
    for _ in range(int(round(t_end / h))):
        rhs = (phi @ x + (g0[:, 0] - g1[:, 0]) * us[-1] + (g0[:, 1] - g1[:, 1]) * us[-1 - n]
               + g1[:, 1] * us[-n])
        x = lhs @ rhs
        us.append(float(-f @ x))
        out.append(x)
    return np.array(out)


def loop_matrices(v, actuator, design):
    """The linear loop at speed v: path errors, the actuator's lag, the controller's model."""
    err = steering.path_error_model(CAR, v)
    k = design.gain(v)
    model = design.actuator_model()
    lag = actuator.tau_s > 0
    n_m = 0 if model is None else model.nstates
    n = 4 + lag + n_m
    a = np.zeros((n, n))
    b_now, b_late, f = np.zeros(n), np.zeros(n), np.zeros(n)
    a[:4, :4] = err.A
    f[:4] = k[:4]
    if lag:
        a[:4, 4] = err.B[:, 0]
        a[4, 4] = -1.0 / actuator.tau_s
        b_late[4] = 1.0 / actuator.tau_s
    else:
        b_late[:4] = err.B[:, 0]
    if n_m:
        a[4 + lag:, 4 + lag:] = model.A
        b_now[4 + lag:] = model.B[:, 0]
        f[4 + lag:] = k[4:]
    return a, b_now, b_late, f


def _verdict(v, actuator, design, extra):
    """Growth of |e_y| over 4 s late in a 24 s run from e_y = 0.1 m (< 1: decays)."""
    a, b_now, b_late, f = loop_matrices(v, actuator, design)
    x0 = np.zeros(a.shape[0])
    x0[0] = 0.1
    e_y = np.abs(delayed_loop(a, b_now, b_late, f, actuator.T_d + extra, x0, 24.0)[:, 0])
    sixth = e_y.size // 6
    return float(e_y[-sixth:].max() / e_y[-2 * sixth:-sixth].max())


@pytest.mark.parametrize("v", [10.0, 20.0, 30.0])
def test_delay_margin_checked_by_simulation_at_0p95_and_1p05(v):
    """Bounded at 0.95 T_max, growing at 1.05 T_max: the delayed loop stepped exactly."""
    design = steering.lqr_schedule(CAR)
    t_max = float(loop_margins(CAR, v, design=design).delay_margin[0])
    assert _verdict(v, Actuator(), design, 0.95 * t_max) < 0.5
    assert _verdict(v, Actuator(), design, 1.05 * t_max) > 2.0


def test_delay_margin_of_the_design_that_knows_the_actuator():
    """T_d = 0.2 s, tau_s = 0.1 s at 20 m/s: its own model of the delay in the loop."""
    design = steering.lqr_schedule(CAR, actuator=LAZY)
    m = loop_margins(CAR, 20.0, design=design, actuator=LAZY)
    t_max = float(m.delay_margin[0])
    assert 0.03 < t_max < 0.1 and m.stable[0]
    # near the margin the loop's slowest mode is slow: 0.82 and 1.22 per 4 s measured
    assert _verdict(20.0, LAZY, design, 0.95 * t_max) < 0.9
    assert _verdict(20.0, LAZY, design, 1.05 * t_max) > 1.1
    assert _verdict(20.0, LAZY, design, t_max) == pytest.approx(1.0, abs=0.01)
    # the design that ignores the actuator is unstable with it (issue 20: 0.11 s of delay)
    ignored = loop_margins(CAR, 20.0, design=steering.lqr_schedule(CAR), actuator=LAZY)
    assert ignored.delay_margin[0] < 0 and not ignored.stable[0]
    assert _verdict(20.0, LAZY, steering.lqr_schedule(CAR), 0.0) > 2.0


def test_margins_agree_with_the_pade_loop_and_the_ideal_loop_transfer():
    m = loop_margins(CAR, 20.0, actuator=LAZY, pade_order=8)
    # the exact phase margin: L_0's at its crossover, turned by -w T_d; Pade's is within 1e-3
    l0 = loop_gain(CAR, 20.0, actuator=LAZY)
    _, pm0, _, _, wgc, _ = ct.stability_margins(l0)
    assert wgc == pytest.approx(m.gain_crossover[0], rel=1e-6)
    assert m.phase_margin[0] == pytest.approx(pm0 - np.degrees(wgc * 0.2), abs=1e-3)
    assert m.delay_margin[0] == pytest.approx(np.radians(m.phase_margin[0]) / wgc, rel=1e-4)
    # without an actuator the loop is steering.loop_transfer's
    ideal = loop_gain(CAR, 20.0, actuator=Actuator())
    w = np.array([0.5, 5.0, 50.0])
    np.testing.assert_allclose(ideal(1j * w), steering.loop_transfer(CAR, 20.0)(1j * w),
                               rtol=1e-10)


def test_margins_cli_table_and_json(capsys):
    code = main(["margins", "--vx", "10", "20", "--delay", "0.2", "--lag", "0.1",
                 "--format", "json"])
    data = json.loads(capsys.readouterr().out)
    want = loop_margins(CAR, [10.0, 20.0], actuator=LAZY)
    assert code == 0 and data["units"]["delay_margin"] == "s"
    np.testing.assert_allclose(data["delay_margin"], want.delay_margin, rtol=1e-12)
    assert data["actuator"]["T_d"] == 0.2 and data["stable"] == [True, True]
    code = main(["margins", "--vx", "20", "--delay", "0.2", "--lag", "0.1",
                 "--ignore-actuator"])
    out = capsys.readouterr().out
    assert code == 0 and "ignores the actuator" in out and out.splitlines()[2].endswith("no")


@pytest.mark.parametrize(("argv", "text"), [
    (["--delay", "-0.2"], "--delay must be finite and >= 0 s, got -0.2"),
    (["--lag", "nan"], "--lag must be finite and >= 0 s, got nan"),
    (["--delay", "0.1", "--pade-order", "0"], "--pade-order must be an integer from 1 to 10"),
])
def test_margins_cli_bad_input_is_one_line_exit_2(capsys, argv, text):
    code = main(["margins", "--vx", "20", *argv])
    err = capsys.readouterr().err
    assert code == 2 and text in err and len(err.strip().splitlines()) == 1


def test_margins_figure():
    ideal = loop_margins(CAR, [10.0, 20.0], actuator=LAZY, design=steering.lqr_schedule(CAR))
    known = loop_margins(CAR, [10.0, 20.0], actuator=LAZY)
    res = plot_margins({"ignores the actuator": ideal, "knows it": known})
    (line,) = res.artists["delay"][1:]
    np.testing.assert_allclose(line.get_ydata(), 1e3 * known.delay_margin)
    assert res.axes.shape == (2, 1) and known.plot().axes.shape == (2, 1)
    plt.close("all")
