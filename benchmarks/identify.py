"""Identification from a drive log (issue 22): accuracy and calibration of the intervals.

Two measurements on synthetic logs of a car (the chapter car with C1 = 55000 and C2 =
70000 N/rad) fitted from the chapter car as the prior (C1 = C2 = 60000 N/rad), on the fast
engine, white noise of 0.1 deg/s on r and 0.05 m/s^2 on a_y:

1. a ``--minutes`` log (default 10) at 10, 20 and 30 m/s sampled at 0.01 s with the
   steer quantised to 0.1 deg (goal: C1, C2 within 2 %), and its CPU time;
2. ``--n`` seeded 60 s logs (default 100) at 0.05 s: how often the 95 % intervals of C1
   and C2 cover the truth (goal 90-99 %: calibrated, not only narrow), without the
   quantisation (the noise the covariance models) and with it (an error in the input,
   seen through the car: autocorrelated residuals, for which the fit takes the
   Newey-West covariance);
3. the steering ratio against K: steering-wheel logs of steady turns at 3, 5 or 10 and
   30 m/s, the slow ones with the closed form's steer: the steady fit's correlation
   against ``identify.ratio_correlation_bound`` (goal below 0.5 with spread speeds);
4. a car nobody here wrote: CommonRoad's single-track drift model (``vehiclemodels``
   ``vehicle_dynamics_std``, BMW 320i parameter set 2, Pacejka tires with wheel spin and
   combined slip, speed held as in the chapter; ``tests/reference.py``) driven through
   steer steps to a_y up to 1 m/s^2 at 10, 20 and 30 m/s: the understeer gradient of the
   steady fit against the slope of that model's own handling diagram at small a_y (its
   steady states solved directly), and the transient fit's yaw-rate RMS against the
   log's. As it comes its tires make it neutral at small slip (stiffness proportional to
   load: no relative comparison); on its rear-wheel drive torque (cruising against a
   resistance of 1 m/s^2) it has a gradient of its own, +0.25 deg/g.

    python benchmarks/identify.py [--n 100] [--minutes 10] [--no-commonroad]
"""

import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))

from lazyveh_ctrl import Vehicle, identify, simulate  # noqa: E402
from lazyveh_ctrl.maneuvers import Maneuver  # noqa: E402

PRIOR = Vehicle.from_preset("chapter")
TRUE = PRIOR.replace(cornering_stiffness_front=55000.0, cornering_stiffness_rear=70000.0)
TRUTH = np.array([55000.0, 70000.0])


def synthetic_log(seed, duration, dt, quantum=None):
    """Speed blocks at 10, 20, 30 m/s, a random sine steer; noise on r and a_y."""
    rng = np.random.default_rng(seed)
    tk = np.arange(0.0, duration + 0.25, 0.5)
    vk = np.array([10.0, 20.0, 30.0])[np.minimum((tk / duration * 3).astype(int), 2)]
    dk = 0.03 * np.sin(2 * np.pi * tk / 4.0) + 0.01 * rng.standard_normal(tk.size)
    t = np.arange(0.0, duration + dt / 2, dt)
    run = simulate(TRUE, Maneuver(tk, vk, dk), timepts=t, outputs=["r", "a_y"])
    d = np.interp(t, tk, dk)
    if quantum is not None:
        d = np.round(d / quantum) * quantum
    noise = identify.PLAN_NOISE
    return identify.read_log({
        "time": t, "v_x": np.interp(t, tk, vk), "delta": d,
        "r": run.outputs[0] + noise["r"] * rng.standard_normal(t.size),
        "a_y": run.outputs[1] + noise["a_y"] * rng.standard_normal(t.size)})


def coverage(n, quantum):
    hits, errors, cpu, hac = np.zeros(2), [], 0.0, 0
    for seed in range(n):
        log = synthetic_log(seed, 60.0, 0.05, quantum)
        t0 = time.process_time()
        fit = identify.fit_transient(log, PRIOR)
        cpu += time.process_time() - t0
        hits += (fit.low <= TRUTH) & (TRUTH <= fit.high)
        errors.append(fit.values / TRUTH - 1)
        hac += fit.notes["covariance"] != "white"
    return hits / n, np.max(np.abs(errors), axis=0), cpu / n, hac


def commonroad_row():
    """CommonRoad's drift model at 10, 20, 30 m/s: neutral as it comes, and on its drive torque."""
    from reference import commonroad_handling_slope, commonroad_steer_steps
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2

    from lazyveh_ctrl.core.model import GRAVITY

    p = parameters_vehicle2()
    ell = p.a + p.b
    loads = np.array([p.m * GRAVITY * p.b, p.m * GRAVITY * p.a]) / ell
    c_lin = -p.tire.p_ky1 * loads  # its tires' slopes at zero slip
    prior = Vehicle(p.m, p.a, p.b, p.I_z, 0.8 * c_lin[0], 1.2 * c_lin[1], name="guess")
    deg_g = math.degrees(1.0) * GRAVITY
    speeds = (10.0, 20.0, 30.0)
    for a_x, why in ((0.0, "as it comes: tire stiffness proportional to load, neutral"),
                     (1.0, "on its rear-wheel drive torque against a resistance of 1 m/s^2")):
        t0 = time.process_time()
        log = identify.read_log(commonroad_steer_steps(
            p, speeds, (0.0, 0.5, 1.0, -0.5, 0.75, 0.25, -1.0, 0.0), a_x=a_x))
        cpu_log = time.process_time() - t0
        t0 = time.process_time()
        steady = identify.fit_steady_state(log, prior)
        transient = identify.fit_transient(log, prior)
        cpu_fit = time.process_time() - t0
        slopes = np.array([commonroad_handling_slope(p, v, a_x=a_x) for v in speeds])
        u, se = steady.notes["understeer_gradient"], steady.stderr[0] * ell
        rel = (f"{u / slopes.mean() - 1:+.2%} of their mean [goal: within 5 %]"
               if abs(slopes.mean()) > 20 * se else "no relative comparison: K ~ 0")
        print(f"CommonRoad vehicle 2 (BMW 320i) {why}; {log.time.size} samples at 10/20/30 "
              f"m/s, a_y up to 1 m/s^2, log {cpu_log:.2f} CPU-s: steady understeer gradient "
              f"{u * deg_g:+.4f} +- {se * deg_g:.4f} deg/g; CommonRoad's own slope at a_y "
              "0.1-1 m/s^2 " + ", ".join(f"{x * deg_g:+.4f}" for x in slopes)
              + f" deg/g (10, 20, 30 m/s): {rel}; transient C1 {transient['C1']:.6g}, C2 "
              f"{transient['C2']:.6g} N/rad (its tires' zero-slip slopes {c_lin[0]:.6g}, "
              f"{c_lin[1]:.6g}), yaw-rate RMS residual {transient.residual_rms['r']:.3g} rad/s "
              f"= {transient.residual_rms['r'] / np.sqrt(np.mean(log.r**2)):.1%} of the log's; "
              f"fits {cpu_fit:.2f} CPU-s")


def ratio_rows():
    """The steering ratio against K: the steady fit at two speeds against the closed form."""
    rng_steps = np.array([0.01, -0.01, 0.03, -0.03, 0.02, -0.02])
    for v_low in (3.0, 5.0, 10.0):
        bound = identify.ratio_correlation_bound(TRUE, v_low, 30.0)
        tk = np.arange(0.0, 42.0 + 0.25, 0.5)
        k = (tk // 3.5).astype(int)
        ramp = np.clip((tk - 3.5 * k) / 0.5, 0, 1)
        steps = np.where(k > 0, rng_steps[(k - 1) % 6], 0.0) * (1 - ramp) + rng_steps[k % 6] * ramp
        steer = steps * np.where(tk < 21.0, bound["steer_ratio"], 1.0)
        vk = np.where(tk < 21.0, v_low, 30.0)
        t = np.arange(0.0, 42.0 + 0.025, 0.05)
        run = simulate(TRUE, Maneuver(tk, vk, steer), timepts=t, outputs=["r", "a_y"])
        rng = np.random.default_rng(1)
        log = identify.read_log({
            "time": t, "v_x": np.interp(t, tk, vk),
            "steering_wheel_angle": 15.0 * np.interp(t, tk, steer),
            "r": run.outputs[0] + identify.PLAN_NOISE["r"] * rng.standard_normal(t.size),
            "a_y": run.outputs[1] + identify.PLAN_NOISE["a_y"] * rng.standard_normal(t.size)})
        fit = identify.fit_steady_state(log, PRIOR)
        print(f"steering ratio, steady turns at {v_low:g} and 30 m/s (the slow ones "
              f"{bound['steer_ratio']:.2f}x the steer): correlation with K and the offset "
              f"{fit.ratio_correlation:.3f}, closed form 2s/(1+s^2) {bound['correlation']:.3f} "
              "[goal: below 0.5 with spread speeds]")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100, help="seeded logs (default 100)")
    ap.add_argument("--minutes", type=float, default=10.0,
                    help="length of the long log [min] (default 10)")
    ap.add_argument("--no-commonroad", action="store_true",
                    help="skip the CommonRoad row (needs commonroad-vehicle-models)")
    args = ap.parse_args(argv)
    quantum = math.radians(0.1)
    print(f"load {os.getloadavg()[0]:.1f}; truth C1 = {TRUTH[0]:g}, C2 = {TRUTH[1]:g} N/rad; "
          "prior 60000, 60000 N/rad")
    log = synthetic_log(0, 60.0 * args.minutes, 0.01, quantum)
    t0 = time.process_time()
    fit = identify.fit_transient(log, PRIOR)
    cpu = time.process_time() - t0
    err = fit.values / TRUTH - 1
    print(f"{args.minutes:g} min log, {log.time.size} samples, 0.1 deg steer quantisation: "
          f"C1 {fit.values[0]:.6g} ({err[0]:+.3%}), C2 {fit.values[1]:.6g} ({err[1]:+.3%}) "
          f"[goal: within 2 %]; {fit.notes['nfev']} evaluations, {cpu:.2f} CPU-s")
    for label, q in (("white noise only", None), ("+ 0.1 deg quantisation", quantum)):
        cover, worst, per, hac = coverage(args.n, q)
        print(f"{args.n} seeded 60 s logs, {label}: 95 % intervals cover C1 in "
              f"{cover[0]:.0%}, C2 in {cover[1]:.0%} [goal 90-99 %]; worst error "
              f"C1 {worst[0]:.2%}, C2 {worst[1]:.2%}; {per:.3f} CPU-s per fit; Newey-West "
              f"covariance in {hac} of them")
    ratio_rows()
    if not args.no_commonroad:
        commonroad_row()


if __name__ == "__main__":
    main()
