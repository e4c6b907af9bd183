"""The constrained MPC (issue 23): solve times at N = 50 and the constraint-binding goals.

Rows (each with its peer, inverse + LQR on the fast closed-loop kernel, in the same run):

1. chapter road 1 at 18 m/s (at 22 it is infeasible) and road 2 at 22 m/s, the chapter
   car and the worn plant (C1 x 1.2, C2 x 0.8), ``inverse`` + MPC (N = ``--horizon``,
   dt = ``--dt``): the max cross-track error against inverse + LQR (goal: at most
   1.2 x + 1 mm where nothing binds), and the OSQP solve time per step (wall, update +
   warm start + solve: median, p99, max; goal median <= 1 ms, p99 <= 5 ms at N = 50),
   iterations, steps not converged;
2. road 2 along a speed ramp 18 -> 24 m/s (the LTV prediction), both plants, the same
   goal;
3. the ``lane-change`` road at 15 m/s with the steer rate limited to 5 deg/s (binding:
   inverse + LQR asks for about 12), ``check=False``: the max cross-track error of both
   (goal: MPC at most half), the largest steer rate against the limit;
4. the same QP two ways at N = 20 (chapter car, 20 m/s, dt 0.05 s, ideal actuator, from
   e_y = 0.3 m, e_psi = -0.02 rad with the rate bound 0.05 rad/s binding): OSQP
   (:class:`lazyveh_ctrl.mpc.MPCController`, a fresh setup + solve, and a re-solve) against
   python-control's ``ct.create_mpc_iosystem`` (scipy SLSQP on the inputs) with the same
   cost, terminal cost and input bound, each problem built first: its output cold (from a
   zero plan) against OSQP's cold solve (also with OSQP's setup added), and warm (from
   its own plan) against a warm step of a closed loop; CPU time; goal >= 100x faster,
   cost within 1 %.

The speed goal's line pools the steps of rows 1 (median and p99, wall and CPU).

    python benchmarks/mpc.py [--horizon 50] [--dt 0.05]
"""

import os

# One BLAS thread unless the environment sets it, before numpy loads (OpenBLAS's idle
# threads spin-wait on the small products of the setup: the DARE 1.4 -> 14 CPU-ms).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

from lazyveh_ctrl import Vehicle, follow_road, roads, speed_profile  # noqa: E402
from lazyveh_ctrl.mpc import MPCController, MPCOptions, prediction_model  # noqa: E402

CAR = Vehicle.from_preset("chapter")
WORN = CAR.replace(cornering_stiffness_front=1.2 * CAR.cornering_stiffness_front,
                   cornering_stiffness_rear=0.8 * CAR.cornering_stiffness_rear)


def _row(name, mpc, lqr, cpu, goal=None):
    rep = mpc.mpc
    c = rep.cpu()
    ratio = mpc.max_cross_track_error / lqr.max_cross_track_error
    verdict = ""
    if goal is not None:
        bound = goal(lqr.max_cross_track_error)
        verdict = (f"  goal <= {bound * 1e3:.2f} mm: "
                   f"{'met' if mpc.max_cross_track_error <= bound else 'NOT met'}")
    print(f"{name:34s} MPC {mpc.max_cross_track_error * 1e3:8.2f} mm  LQR "
          f"{lqr.max_cross_track_error * 1e3:9.2f} mm  ratio {ratio:6.2f}{verdict}\n"
          f"{'':34s} solve wall median {rep.median * 1e3:.3f} p99 {rep.p99 * 1e3:.3f} max "
          f"{rep.max * 1e3:.3f} ms; CPU median {c['median'] * 1e3:.3f} p99 "
          f"{c['p99'] * 1e3:.3f} max {c['max'] * 1e3:.3f} ms; iter median "
          f"{np.median(rep.iterations):.0f} max {rep.iterations.max()}; completed "
          f"{len(rep.completed)}, not converged {len(rep.fallbacks)}/{rep.solve_times.size}; "
          f"slack {len(rep.slack)}; run {cpu:.2f} CPU-s")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizon", type=int, default=50)
    ap.add_argument("--dt", type=float, default=0.05)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", DeprecationWarning)
    opts = MPCOptions(horizon=args.horizon, dt=args.dt)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores, "
          f"OPENBLAS_NUM_THREADS {os.environ['OPENBLAS_NUM_THREADS']}; N = {opts.horizon}, "
          f"dt = {opts.dt:g} s")
    pooled = []
    for road, v in ((roads.chapter_road_1(), 18.0), (roads.chapter_road_2(), 22.0)):
        for plant, tag in ((CAR, "model"), (WORN, "worn")):
            t0 = time.process_time()
            mpc = follow_road(CAR, road, v, law="inverse", feedback="mpc", mpc=opts,
                              plant=plant)
            cpu = time.process_time() - t0
            lqr = follow_road(CAR, road, v, law="inverse", feedback="lqr", plant=plant)
            _row(f"{road.name} {v:g} m/s {tag}", mpc, lqr, cpu,
                 goal=lambda e: 1.2 * e + 1e-3)
            pooled.append(mpc.mpc)
    wall = np.concatenate([r.solve_times for r in pooled])
    cpu_steps = np.concatenate([r.cpu_times for r in pooled])
    verdict = []
    for what, x in (("wall", wall), ("CPU", cpu_steps)):
        med, p99 = np.median(x), np.percentile(x, 99)
        ok = med <= 1e-3 and p99 <= 5e-3
        verdict.append(f"{what} median {med * 1e3:.3f} ms, p99 {p99 * 1e3:.3f} ms: "
                       f"{'met' if ok else 'NOT met'}")
    print(f"speed goal at N = {opts.horizon} (median <= 1 ms, p99 <= 5 ms; {wall.size} "
          f"steps of rows 1): " + "; ".join(verdict))
    road = roads.chapter_road_2()
    ramp = speed_profile.table([0.0, road.length], [18.0, 24.0], name="18 -> 24 m/s")
    for plant, tag in ((CAR, "model"), (WORN, "worn")):
        t0 = time.process_time()
        mpc = follow_road(CAR, road, ramp, law="inverse", feedback="mpc", mpc=opts,
                          plant=plant)
        cpu = time.process_time() - t0
        lqr = follow_road(CAR, road, ramp, law="inverse", feedback="lqr", plant=plant)
        _row(f"{road.name} 18 -> 24 m/s {tag}", mpc, lqr, cpu, goal=lambda e: 1.2 * e + 1e-3)
    rate = np.deg2rad(5.0)
    road = roads.Road.from_preset("lane-change")
    t0 = time.process_time()
    mpc = follow_road(CAR, road, 15.0, law="inverse", feedback="mpc", mpc=opts,
                      delta_rate_max=rate, check=False)
    cpu = time.process_time() - t0
    lqr = follow_road(CAR, road, 15.0, law="inverse", feedback="lqr", delta_rate_max=rate,
                      check=False)
    _row("lane-change 15 m/s, 5 deg/s", mpc, lqr, cpu, goal=lambda e: 0.5 * e)
    print(f"  largest steer rate / limit: MPC {mpc.max_delta_rate / rate:.12f}, LQR "
          f"{lqr.max_delta_rate / rate:.12f} (its actuator: {lqr.actuator_limits}); "
          f"not converged at t = {[round(t, 2) for t, _ in mpc.mpc.fallbacks]}")

    peer()


def peer(n=20, dt=0.05, rmax=0.05, reps=20):
    """Row 3: the same QP by OSQP and by python-control's ``create_mpc_iosystem``."""
    import control as ct
    import control.optimal as opt

    o = MPCOptions(horizon=n, dt=dt, lane_half_width=100.0)
    m = prediction_model(CAR, 20.0, o)
    nx = m.A.shape[0]
    x0 = np.zeros(nx)
    x0[0], x0[2] = 0.3, -0.02
    z = np.zeros(n + 1)
    setup, cold = [], []
    for _ in range(reps):  # a fresh setup (DARE, sparse QP, OSQP factorisation), a cold solve
        t0 = time.process_time()
        ctrl = MPCController(m, o, np.inf, rmax, np.inf)
        t1 = time.process_time()
        ctrl.step(x0, z, z, z)
        setup.append(t1 - t0)
        cold.append(time.process_time() - t1)
    w_osqp = ctrl.plan[ctrl.i_w:ctrl.i_w + n].copy()
    warm, x = [], x0.copy()  # the steps of a closed loop on the model, warm-started
    ctrl = MPCController(m, o, np.inf, rmax, np.inf)
    for _ in range(reps):
        w0, info = ctrl.step(x, z, z, z)
        warm.append(info.cpu_seconds)
        x = m.A @ x + m.B[:, 0] * w0

    def cost(w):
        x, j = x0.copy(), 0.0
        for k in range(n):
            j += x @ m.Q @ x + m.r_w * w[k] ** 2
            x = m.A @ x + m.B[:, 0] * w[k]
        return j + x @ ctrl.p_terminal @ x

    sys = ct.ss(m.A, m.B, np.eye(nx), 0, dt)
    pc = opt.create_mpc_iosystem(
        sys, np.arange(n + 1) * dt, opt.quadratic_cost(sys, m.Q, np.array([[m.r_w]])),
        [opt.input_range_constraint(sys, [-rmax], [rmax])],
        terminal_cost=opt.quadratic_cost(sys, ctrl.p_terminal, None))
    t0 = time.process_time()
    pc_w0 = pc.output(0.0, np.zeros(pc.nstates), x0)[0]
    t_cold = time.process_time() - t0
    plan = pc.dynamics(0.0, np.zeros(pc.nstates), x0)  # its plan: the inputs at N+1 points
    t0 = time.process_time()
    pc.output(0.0, plan, x0)  # warm: from its own solution
    t_warm = time.process_time() - t0
    w_ct = np.asarray(plan)[:n]
    c_setup, c_cold = float(np.median(setup)), float(np.median(cold))
    c_warm = float(np.median(warm))
    print(f"same QP at N = {n} (CPU time): OSQP setup {c_setup * 1e3:.3f} ms, then a cold "
          f"solve {c_cold * 1e3:.3f} ms, a warm closed-loop step median {c_warm * 1e3:.3f} ms; "
          f"ct.create_mpc_iosystem's output (its problem built) cold {t_cold * 1e3:.0f} ms, "
          f"warm from its own plan {t_warm * 1e3:.0f} ms: {t_cold / c_cold:.0f}x cold, "
          f"{t_warm / c_warm:.0f}x warm, {t_cold / (c_setup + c_cold):.0f}x cold with our "
          "setup (goal >= 100x)")
    print(f"  cost OSQP {cost(w_osqp):.9g}, python-control {cost(w_ct):.9g} "
          f"({cost(w_ct) / cost(w_osqp) - 1:+.2e}, goal within 1 %); first move "
          f"{w_osqp[0]:+.6f} / {pc_w0:+.6f} rad/s; largest |rate| - bound: python-control "
          f"{np.abs(w_ct).max() - rmax:+.1e}, OSQP {np.abs(w_osqp).max() - rmax:+.1e} rad/s")


if __name__ == "__main__":
    main()
