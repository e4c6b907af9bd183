"""Issue 20 item 5: life above the critical speed.

An oversteer car above its critical speed v_c (eq. 1.30) is unstable: a run
of it without feedback grows until it passes the divergence bound, which is
the run's result (``DivergenceError``, CLI exit 3), not a bad input. The
static and preview laws need a steady state and say so; the inverse law
needs none (its poles are the zeros of the steer-to-path-curvature transfer
function, in the left half plane at every speed), and inverse + LQR holds the
car on the road.
"""

import ast
import json
import pathlib
import re

import control as ct
import numpy as np
import pytest
from reference import piecewise_dop853
from scipy.integrate import solve_ivp

from lazyveh_ctrl import Maneuver, Vehicle, lateral_plant, roads, simulate, steering
from lazyveh_ctrl.cli import main
from lazyveh_ctrl.core.integrate import DIVERGENCE_BOUND
from lazyveh_ctrl.core.model import lateral_acceleration, state_matrices
from lazyveh_ctrl.errors import (
    CriticalSpeedError,
    DivergenceError,
    InputDivergenceError,
    LazyVehError,
)
from lazyveh_ctrl.follow import FollowOptions, follow_road, prepare_follow
from lazyveh_ctrl.plant import critical_speeds

DEMO = Vehicle.from_preset("oversteer-demo")
V_C = float(critical_speeds(DEMO.params))
#: The goals' speed: 1.2 v_c = 32.86 m/s.
V_GOAL = 1.2 * V_C
#: The plant 2 % off the model: C2 x 0.98 (its v_c is 26.58 m/s).
WORN = DEMO.replace(cornering_stiffness_rear=0.98 * DEMO.cornering_stiffness_rear,
                    name="worn")
ROAD_2 = roads.chapter_road_2()


def _unstable_pole(car, v):
    a, _ = state_matrices(car.params, v)
    return float(np.max(np.linalg.eigvals(a).real))


# -- the error: a result, not a bad input -------------------------------------------------------

def test_a_diverging_run_is_a_result_naming_the_time_and_the_bound():
    """Above v_c from rest: DivergenceError (an ArithmeticError, not a LazyVehError), at the
    first sample past the bound by DOP853 on the same inputs; a stable car driven there by
    a 1000-rad steer is an InputDivergenceError, a bad input too."""
    assert not issubclass(DivergenceError, LazyVehError | ValueError)
    assert issubclass(DivergenceError, ArithmeticError)
    assert issubclass(InputDivergenceError, DivergenceError)
    assert issubclass(InputDivergenceError, LazyVehError)
    man = Maneuver([0.0, 1.0, 8.0], [40.0] * 3, [0.0, 0.01, 0.01], x0=np.zeros(5), name="up")
    t = man.timepts(0.05)
    with pytest.raises(DivergenceError) as info:
        simulate(DEMO, man, timepts=t)
    exc = info.value
    assert type(exc) is DivergenceError
    assert (exc.signal, exc.bound, exc.unit) == ("v_y", DIVERGENCE_BOUND, "m/s")
    assert exc.label == "oversteer-demo: up" and "critical speed 27.3861 m/s" in exc.cause
    # the independent engine, DOP853 on (v_y, r) (the pose spins, and does not feed back):
    # the first sample past the bound is the error's time
    a, b = state_matrices(DEMO.params, 40.0)
    pieces = [solve_ivp(lambda tt, x: a @ x + b * np.interp(tt, man.time, man.delta),
                        (t0, t1), x0, method="DOP853", rtol=1e-12, atol=1e-12,
                        t_eval=t[(t >= t0) & (t <= t1)])
              for t0, t1, x0 in ((0.0, 1.0, np.zeros(2)),)]
    pieces.append(solve_ivp(lambda tt, x: a @ x + b * 0.01, (1.0, 8.0), pieces[0].y[:, -1],
                            method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t[t > 1.0]))
    v_y = np.concatenate([p.y[0] for p in pieces])
    first = int(np.argmax(np.abs(v_y) > DIVERGENCE_BOUND))
    assert first > 0 and exc.time == t[first]
    assert np.isclose(exc.states[0], v_y[first], rtol=1e-9)
    # below v_c the car is stable: its inputs are to blame
    chapter = Vehicle.from_preset("chapter")
    with pytest.raises(InputDivergenceError, match="stable there"):
        simulate(chapter, Maneuver([0.0, 1.0], [20.0, 20.0], [1000.0, 1000.0]))


def test_simulate_above_v_c_needs_an_x0_and_says_so():
    man = Maneuver([0.0, 1.0], [40.0, 40.0], [0.0, 0.0])
    with pytest.raises(CriticalSpeedError, match=r"for the default initial state.*give the "
                                                 r"maneuver an x0"):
        simulate(DEMO, man)
    with pytest.raises(CriticalSpeedError, match="give the maneuver an x0"):
        man.initial_state(DEMO)
    # the QSS check of the breakpoints skips those without a steady state
    assert man.check(DEMO) == 0.0


# -- the inverse law above v_c: its zeros, not its poles ----------------------------------------

def test_the_inverse_exists_and_is_stable_above_v_c_its_poles_the_zeros_in_closed_form():
    """The poles of the inverse are the zeros of P = a_y/(v_x^2 delta): s^2 + C2 a2 l/(I_z v)
    s + C2 l/I_z, in Re s < 0 at every speed; its DC gain 1/S_kappa = l (1 + K v^2) is 0 at
    v_c and < 0 above (a zero in Re s > 0: non-minimum-phase, not unstable)."""
    l_, c2, a2, iz = DEMO.wheelbase, DEMO.cornering_stiffness_rear, DEMO.a2, DEMO.yaw_inertia
    for v in (V_C, np.nextafter(V_C, np.inf), V_GOAL, 2 * V_C):
        inv = steering.inverse_system(DEMO, float(v))
        closed_form = np.roots([1.0, c2 * a2 * l_ / (iz * v), c2 * l_ / iz])
        assert np.allclose(np.sort_complex(inv.poles()), np.sort_complex(closed_form),
                           rtol=1e-10)
        assert np.all(inv.poles().real < 0)
        p = steering.path_curvature_tf(DEMO, float(v))
        s = 1j * np.array([0.1, 1.0, 10.0])
        assert np.allclose(p(s) * inv(s), 1.0, rtol=1e-10)
        dc = l_ * (1 + DEMO.stability_factor * v**2)
        assert float(ct.dcgain(inv)) == pytest.approx(dc, abs=1e-9)
    assert np.max(steering.inverse_system(DEMO, V_GOAL).zeros().real) > 0
    print(f"1.2 v_c: plant poles {np.linalg.eigvals(state_matrices(DEMO.params, V_GOAL)[0])}, "
          f"inverse poles {steering.inverse_system(DEMO, V_GOAL).poles()}")


def test_the_static_and_preview_laws_need_a_steady_state_and_say_so():
    t = np.linspace(0.0, 1.0, 11)
    for law in steering.STEADY_STATE_LAWS:
        with pytest.raises(CriticalSpeedError, match=f"for the {law} law, which steers the "
                                                     "steady state.*inverse law needs none"):
            steering.feedforward(DEMO, ROAD_2, V_GOAL, t, law)
        with pytest.raises(CriticalSpeedError, match=f"{law} law"):  # check=False or not
            prepare_follow(DEMO, ROAD_2, V_GOAL, FollowOptions(law=law, check=False))
    steering.check_law_speed(DEMO, 0.999 * V_C, "static")  # below v_c: a steady state


def test_the_inverse_feedforward_above_v_c_follows_the_road_curvature_exactly():
    """Above v_c the nominal is the inverse's own state (the model's held-steer response
    grows): the model's path curvature a_y/v_x^2 is the road's at every sample, from rest."""
    t = np.linspace(0.0, 8.0, 161)
    ff = steering.feedforward(DEMO, ROAD_2, V_GOAL, t, "inverse")
    kappa_p = lateral_acceleration(DEMO.params, V_GOAL, ff.v_y, ff.r, ff.delta) / V_GOAL**2
    assert np.max(np.abs(kappa_p - ff.kappa_ref)) < 1e-12 * np.max(np.abs(ff.kappa_ref))
    assert ff.v_y[0] == ff.r[0] == 0.0 and np.max(np.abs(ff.kappa_ref)) > 0
    # python-control: the steer by the public inverse (another realisation, from its zero
    # state = rest), the states by the model in series with it, the unstable pole cancelled
    inv = steering.inverse_system(DEMO, V_GOAL)
    delta = ct.forced_response(inv, t, ff.kappa_ref).outputs
    assert np.max(np.abs(delta - ff.delta)) < 1e-10 * np.max(np.abs(ff.delta))
    plant = lateral_plant(DEMO, V_GOAL)
    for name, got in (("v_y", ff.v_y), ("r", ff.r)):
        nominal = ct.minreal(ct.tf(plant[name, "delta"]) * ct.tf(inv), verbose=False)
        assert np.all(nominal.poles().real < 0)  # the pole at +0.699 1/s cancelled
        want = ct.forced_response(nominal, t, ff.kappa_ref).outputs
        assert np.max(np.abs(want - got)) < 1e-8 * np.max(np.abs(got)), name


# -- the goals ----------------------------------------------------------------------------------

def test_goal_inverse_and_lqr_hold_the_oversteer_car_at_1_2_v_c_on_road_2():
    """Goal: within 0.5 m of the road (0.131 m), the model and the plant 2 % off it."""
    for plant in (None, WORN):
        res = follow_road(DEMO, ROAD_2, V_GOAL, plant=plant, law="inverse", feedback="lqr",
                          check=False)
        assert res.max_cross_track_error < 0.5, res.max_cross_track_error
        assert not res.left_road() and abs(res.final_heading_error) < 1e-3
        print(plant and plant.name, res.max_cross_track_error)


@pytest.fixture(scope="module")
def worn_open_loop():
    """The inverse law alone on the worn plant: the setup, the error and the states."""
    setup = prepare_follow(DEMO, ROAD_2, V_GOAL, FollowOptions(law="inverse", check=False,
                                                              dt=0.05), plant=WORN)
    with pytest.raises(DivergenceError) as info:
        follow_road(DEMO, ROAD_2, V_GOAL, plant=WORN, options=setup.options)
    t, ff = setup.timepts, setup.feedforward
    k = int(np.searchsorted(t, info.value.time - 2.0))  # the part before the divergence
    x0 = setup.initial_states(WORN.params[None])[0]
    man = Maneuver(t[:k], np.full(k, V_GOAL), ff.delta[:k], x0=x0)
    states = np.asarray(simulate(WORN, man, timepts=t[:k]).states)
    return setup, info.value, states, t[:k]


def test_goal_without_feedback_a_plant_2_percent_off_diverges(worn_open_loop):
    """The result of the run (10.99 s), and before it the fast engine is DOP853's."""
    setup, exc, states, t = worn_open_loop
    assert type(exc) is DivergenceError and not isinstance(exc, LazyVehError)
    assert 9.0 < exc.time < 12.0 and exc.bound == DIVERGENCE_BOUND
    assert exc.label == "worn: road chapter-road-2"
    ref = piecewise_dop853(WORN.params, t, np.full(t.size, V_GOAL), setup.feedforward.delta[
        :t.size], states[:, 0])
    scale = np.max(np.abs(ref), axis=1)
    assert scale[0] > 100.0  # it is diverging
    assert np.all(np.max(np.abs(states[:2] - ref[:2]), axis=1) < 1e-10 * scale[:2])
    assert np.all(np.max(np.abs(states[2:] - ref[2:]), axis=1) < 1e-6 * scale[2:])


def test_goal_the_model_error_grows_at_the_unstable_pole_s_rate(worn_open_loop):
    """|v_y - v_y nominal| grows as exp(lambda t), lambda the worn plant's unstable
    eigenvalue (0.816 1/s; the model's is 0.699): the fitted rate over the last 3 s before
    the part's end within 2 % of it."""
    setup, exc, states, t = worn_open_loop
    error = np.abs(states[0] - setup.feedforward.v_y[:t.size])
    late = t >= t[-1] - 3.0
    rate = np.polyfit(t[late], np.log(error[late]), 1)[0]
    lam = _unstable_pole(WORN, V_GOAL)
    assert rate == pytest.approx(lam, rel=0.02), (rate, lam)
    assert abs(rate - lam) < abs(rate - _unstable_pole(DEMO, V_GOAL))
    print(f"rate {rate:.4f} 1/s, eigenvalue {lam:.4f} 1/s")


# -- the CLI: a result, exit 3; the hint is true ------------------------------------------------

def _cli(capsys, argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_prints_a_divergence_as_a_result_exit_3(capsys, tmp_path):
    path = tmp_path / "up.toml"
    path.write_text('[maneuver]\nname = "up"\nx0 = [0.0, 0.0, 0.0, 0.0, 0.0]\n'
                    "time = [0.0, 1.0, 8.0]\nv_x = [40.0, 40.0, 40.0]\n"
                    "delta = [0.0, 0.01, 0.01]\n")
    argv = ["maneuver", "--preset", "oversteer-demo", "--file", path, "--dt", "0.05"]
    code, out, err = _cli(capsys, argv)
    assert (code, err) == (3, "")
    assert out.startswith("diverged at t = 5.25 s: v_y passed the divergence bound 1000 m/s "
                          "(oversteer-demo: up); the motion diverges"), out
    code, out, err = _cli(capsys, [*argv, "--format", "json"])
    got = json.loads(out)
    assert code == 3 and got["diverged"] is True and got["time"] == 5.25
    assert got["bound"] == DIVERGENCE_BOUND and got["units"] == {"time": "s", "bound": "m/s"}
    # short of the bound: the run is the result, with no QSS above v_c to compare
    path.write_text(path.read_text().replace("8.0]", "2.0]"))
    code, out, err = _cli(capsys, argv)
    assert code == 0 and "no quasi-steady state at or above the critical speed 27.3861" in out
    assert all(line.split()[1:6] == ["-"] * 5 for line in out.splitlines()
               if line.split()[:1] in (["v_y"], ["r"], ["a_y"]))
    # without the x0: one line naming it, exit 2
    path.write_text(path.read_text().replace("x0 = [0.0, 0.0, 0.0, 0.0, 0.0]\n", ""))
    code, out, err = _cli(capsys, argv)
    assert code == 2 and out == "" and "give the maneuver an x0" in err


def test_cli_follow_the_hint_pass_no_check_is_true(capsys):
    """The static law above v_c: one line, exit 2, no --no-check hint (it would not run);
    the inverse law: 'not feasible (pass --no-check ...)', and with --no-check it runs:
    alone it diverges (exit 3), with LQR it stays on the road (exit 0)."""
    base = ["follow", "--preset", "oversteer-demo", "--road", "chapter-road-2", "--vx", 40,
            "--dt", 0.05]
    code, out, err = _cli(capsys, [*base, "--law", "static"])
    assert code == 2 and out == "" and "static law" in err and "--no-check" not in err
    code, out, err = _cli(capsys, [*base, "--law", "inverse"])
    assert code == 3 and "(pass --no-check to simulate anyway)" in err
    code, out, err = _cli(capsys, [*base, "--law", "inverse", "--no-check"])
    assert (code, err) == (3, "") and out.startswith("diverged at t = "), out
    code, out, err = _cli(capsys, [*base, "--law", "inverse", "--no-check", "--feedback", "lqr",
                                   "--format", "json"])
    assert code == 0 and json.loads(out)["left_road"] is False


# -- one critical-speed comparison --------------------------------------------------------------

def test_one_comparison_against_the_critical_speed():
    """Every comparison that names the critical speed (v_c, critical_speed(s), CRITICAL_*)
    is plant.below_critical's, or a named band of its own (near_critical's 2 %, the
    CRITICAL_FRACTION of speed grids), or an identity test. Only the files with a line
    that holds such a name and a comparison operator are parsed, and only the statements
    on the lines that name it are walked."""
    package = pathlib.Path(__file__).parent.parent / "lazyveh_ctrl"
    name = re.compile(r"critical|\bv_c\b|\bvc\b", re.IGNORECASE)
    compare = re.compile(r"<|(?<!-)>|[=!]=")
    found = []
    for path in sorted(package.rglob("*.py")):
        text = path.read_text()
        named = [(i, line) for i, line in enumerate(text.splitlines(), 1)
                 if name.search(line)]
        if not any(compare.search(line) for _, line in named):
            continue
        lines = [i for i, _ in named]
        for node in _nodes_on(ast.parse(text), lines):
            if not isinstance(node, ast.Compare):
                continue
            names = {n.id for n in ast.walk(node) if isinstance(n, ast.Name)} | {
                n.attr for n in ast.walk(node) if isinstance(n, ast.Attribute)}
            if not any(name.search(n) for n in names):
                continue
            if all(isinstance(op, ast.Is | ast.IsNot) for op in node.ops):
                continue
            if names & {"_NEAR_CRITICAL", "CRITICAL_FRACTION"}:
                continue
            found.append(f"{path.relative_to(package)}:{node.lineno}")
    tree = ast.parse((package / "plant.py").read_text())
    func = next(n for n in tree.body if isinstance(n, ast.FunctionDef)
                and n.name == "below_critical")
    line = next(n.lineno for n in ast.walk(func) if isinstance(n, ast.Compare))
    assert found == [f"plant.py:{line}"], found


def _nodes_on(tree, lines):
    """The nodes of ``tree`` whose lines hold one of ``lines`` (the rest is not walked)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            start = getattr(child, "lineno", None)
            if start is None or any(start <= n <= child.end_lineno for n in lines):
                stack.append(child)


def test_cli_follow_the_worn_plant_through_plant_vehicle_diverges_lqr_holds_it(capsys, tmp_path):
    """The goal's plant through --plant-vehicle: the inverse alone diverges (the run's
    result, exit 3, at the library's time), inverse + LQR keeps it within 0.5 m."""
    path = tmp_path / "worn.toml"
    path.write_text("[vehicle]\n" + "".join(
        f"{k} = {getattr(WORN, k)!r}\n" for k in ("mass", "a1", "a2", "yaw_inertia",
                                                    "cornering_stiffness_front",
                                                    "cornering_stiffness_rear")))
    base = ["follow", "--preset", "oversteer-demo", "--plant-vehicle", path, "--road",
            "chapter-road-2", "--vx", repr(V_GOAL), "--law", "inverse", "--no-check",
            "--dt", 0.05, "--format", "json"]
    code, out, err = _cli(capsys, base)
    got = json.loads(out)
    assert (code, err) == (3, "") and got["diverged"] is True
    assert 9.0 < got["time"] < 12.0 and got["signal"] == "v_y"
    code, out, err = _cli(capsys, [*base, "--feedback", "lqr"])
    got = json.loads(out)
    assert code == 0 and got["max_cross_track_error"] < 0.5 and not got["left_road"]
