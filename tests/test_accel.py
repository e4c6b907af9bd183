"""The kernel choice (core/accel.py): numpy the default, numba the optional compiled twin."""

import os
import pathlib
import sys

import pytest

from lazyveh_ctrl.core import accel
from lazyveh_ctrl.errors import KernelUnavailableError, LazyVehError, OptionError

PACKAGE = pathlib.Path(__file__).parent.parent / "lazyveh_ctrl"


def test_kernel_choice_and_its_errors():
    assert accel.DEFAULT_KERNEL == "numpy" == accel.KERNELS[0]
    assert accel.check_kernel("numpy") == "numpy"
    assert accel.check_kernel("numba") == "numba"  # the [fast] extra is in the test extra
    for bad in ("cuda", "NUMBA", None, ["numba"]):
        with pytest.raises(OptionError, match=r"^kernel must be one of 'numpy', 'numba'; got "):
            accel.check_kernel(bad)


def test_numba_not_installed_is_one_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "numba", None)  # `import numba` raises ImportError
    with pytest.raises(KernelUnavailableError) as info:
        accel.check_kernel("numba")
    exc = info.value
    assert isinstance(exc, OptionError) and isinstance(exc, LazyVehError)
    assert exc.argument == "kernel"
    assert str(exc).startswith("kernel='numba' needs numba, which cannot be imported here (")
    assert 'pip install "lazyveh-ctrl[fast]"' in str(exc) and "kernel='numpy'" in str(exc)
    assert str(exc.named({"kernel": "--kernel"})).startswith("--kernel='numba' needs numba")
    assert accel.check_kernel("numpy") == "numpy"  # the reference needs nothing


def test_numba_cache_is_never_in_the_source_tree(monkeypatch, tmp_path):
    # numba reads NUMBA_CACHE_DIR again before each compilation: set it first, so that
    # monkeypatch restores it (and no later compilation in this process writes in-tree)
    accel.numba_module()
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    default = pathlib.Path(accel.cache_dir()).resolve()
    assert not default.is_relative_to(PACKAGE.parent.resolve())
    import tempfile

    assert default.parent == pathlib.Path(tempfile.gettempdir()).resolve()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert accel.cache_dir() == str(tmp_path)
    numba = accel.numba_module()
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path)
    assert accel.kernel_label("numba") == f"numba {numba.__version__}"
    assert accel.kernel_label("numpy").startswith("numpy ")


# -- the compiled twin of the closed-loop kernel (kernel="numba") ----------------------
# Every test that runs it uses the module fixture `twin`: they share one xdist worker
# (tests/conftest.py groups a module fixture's tests), which compiles the kernels once
# per run (or loads them from numba's cache, core.accel.cache_dir).

import numpy as np  # noqa: E402

from lazyveh_ctrl import Vehicle, roads, sweep  # noqa: E402
from lazyveh_ctrl.core import closedloop, geometry  # noqa: E402

CAR = Vehicle.from_preset("chapter")
GAIN = (0.5, 0.082, 1.56, 0.139)  # about the chapter car's LQR at 22 m/s
SPREAD = {"cornering_stiffness_front": 0.2, "cornering_stiffness_rear": 0.2, "mass": 0.1,
          "yaw_inertia": 0.1}


def _cars(n, seed):
    rng = np.random.default_rng(seed)
    p = np.repeat(CAR.params[None], n, axis=0)
    p[:, 4:6] *= rng.uniform(0.8, 1.2, (n, 2))
    p[:, [0, 3]] *= rng.uniform(0.9, 1.1, (n, 2))
    return p


def _setups(roll=None):
    pieces = geometry.chain([100.0, 30.0, 100.0], [0.0, 0.0, 0.005], [0.0, 0.005, 0.005])
    v = 23.0
    t = np.linspace(0.0, 230.0 / v, 251)
    s = geometry.evaluate(pieces, v * t)
    ff = CAR.params[1:3].sum() * s[3]  # the kinematic steer l kappa
    closed = closedloop.closed_loop_setup(pieces, v, t, ff, GAIN, roll=roll)
    # without feedback and with a steer 0.02 rad off, the cars leave the road (> 2 m)
    opened = closedloop.closed_loop_setup(pieces, v, t, ff + 0.02, roll=roll)
    return closed, opened


@pytest.fixture(scope="module")
def twin():
    """A short road (a line, a clothoid, an arc: joins, a local clothoid expansion and
    windows of one line or arc for the cars off the road), closed and open loop."""
    closed, opened = _setups()
    params = _cars(11, 5)  # two tiles of 8 cars, the second padded
    x0 = np.zeros((11, 5))
    x0[:, 2] = np.linspace(-0.05, 0.05, 11)  # initial cross-track errors [m]
    yield closed, opened, params, x0


def _agree(a, b):
    for name in closedloop.FollowMetrics.__dataclass_fields__:
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-12, atol=1e-12,
                                   err_msg=name)


def test_compiled_kernel_agrees_with_numpy_to_1e12(twin):
    closed, opened, params, x0 = twin
    for setup in (closed, opened):
        numpy_ = closedloop.closed_loop_metrics(setup, params, x0)
        numba_ = closedloop.closed_loop_metrics(setup, params, x0, kernel="numba")
        _agree(numpy_, numba_)
    # the open loop's cars left the road, on windows of one line or arc and on others
    e = numba_.max_cross_track_error
    assert np.all(e > 2.0 * closedloop.LOCAL_OFFSET_RANGE), e
    arc = geometry.window_arc(opened.pieces, opened.s_ref)
    assert 0 < np.isnan(arc).sum() < arc.size
    # the closed loop stayed within the local range, across both joins
    assert np.all(closedloop.closed_loop_metrics(closed, params, x0, kernel="numba")
                  .max_cross_track_error < closedloop.LOCAL_OFFSET_RANGE)


def test_compiled_kernel_runs_each_car_as_alone(twin):
    closed, opened, params, x0 = twin
    for setup in (closed, opened):
        batch = closedloop.closed_loop_metrics(setup, params, x0, kernel="numba")
        for i in (0, 10):
            one = closedloop.closed_loop_metrics(setup, params[i], x0[i], kernel="numba")
            for name in closedloop.FollowMetrics.__dataclass_fields__:
                assert getattr(one, name)[0] == getattr(batch, name)[i], name


def test_compiled_kernel_refuses_what_it_does_not_run(twin):
    closed, _, params, x0 = twin
    act = closedloop.actuator_stages(closed.timepts, closed.substeps, T_d=0.02)
    lagged = closedloop.closed_loop_setup(closed.pieces, closed.v_x, closed.timepts,
                                          np.zeros(closed.timepts.size), GAIN, actuator=act)
    with pytest.raises(OptionError, match=r"^kernel='numba' runs the linear plant at a "
                       r"constant speed with the ideal actuator; this run has a steering "
                       r"actuator: use kernel='numpy'$"):
        closedloop.closed_loop_metrics(lagged, params, x0, kernel="numba")
    with pytest.raises(OptionError, match="this run has a saturating plant"):
        closedloop.check_compiled(closed, "numba", plant_rhs=lambda *a: a)
    with pytest.raises(OptionError, match=r"^kernel must be one of"):
        closedloop.closed_loop_metrics(closed, params, x0, kernel="fortran")


def test_sweep_on_the_compiled_kernel(twin):
    road = roads.Road((roads.Line(40.0), roads.Clothoid(20.0, 0.0, 0.005), roads.Arc(40.0, 0.005)),
                      roads.Start(0.0, 0.0, 0.0), "short")
    kw = {"spread": SPREAD, "n": 3, "seed": 7, "road": road, "v_x": 22.0}
    # the open loop on the kernel (no LQR schedule to design: the cheapest sweep setup)
    ref = sweep("follow", CAR, **kw, law="static", backend="kernel")
    got = sweep("follow", CAR, **kw, law="static", backend="kernel", kernel="numba")
    assert got.parameters == ref.parameters and got.metrics == ref.metrics
    for a, b in zip(ref.records, got.records, strict=True):
        np.testing.assert_allclose([b[k] for k in a], [a[k] for k in a], rtol=1e-12, atol=1e-12)
    with pytest.raises(OptionError, match=r"^kernel='numba' runs the kernel's metrics-only "
                       r"mode; this sweep takes run_follow"):
        sweep("follow", CAR, **kw, law="static", kernel="numba")
    with pytest.raises(OptionError, match=r"^kernel='numba' runs sweep\('follow', \.\.\.\)'s"):
        sweep("simulate", CAR, spread=SPREAD, n=2, seed=1, maneuver=None, kernel="numba")
    # numba's cache is in its folder, never beside the source
    assert not [p for p in PACKAGE.rglob("*") if p.suffix in (".nbi", ".nbc")]


def test_no_numba_at_import(fresh_python):
    """No JIT at import: the package and the kernels' modules do not import numba (nor
    does a lean CLI command: tests/test_cli.py's HEAVY has numba, so the CLI start-up
    goal holds with the extra installed)."""
    run = fresh_python.run("import lazyveh_ctrl\nfrom lazyveh_ctrl import sweep\n"
                           "from lazyveh_ctrl.core import accel, closedloop\n"
                           "accel.check_kernel('numpy')\n")
    assert run.returncode == 0, run.stderr[-2000:]
    assert "lazyveh_ctrl.core.closedloop" in run.modules
    assert not [m for m in run.modules if m.split(".")[0] in ("numba", "llvmlite")]


def test_compiled_projection_of_far_points_is_project_frames(twin):
    """The compiled kernel's projection of a car off the road (a window of one line or arc,
    or two pieces with a clothoid: its ends, the convexity bound, the bracketed Newton on
    scipy's Fresnel integrals) against core.geometry.project_frame, on chapter road 2."""
    from lazyveh_ctrl.core import _closedloop_numba as twin_kernel

    pieces = roads.chapter_road_2().pieces
    rng = np.random.default_rng(19)
    s_ref = rng.uniform(-40.0, 1000.0, 400)
    w = geometry.frame_windows(pieces, s_ref)
    assert set(np.unique(w[0])) == {0.0, 1.0}  # one line or arc, and two pieces
    r, phi = rng.uniform(2.0, 400.0, s_ref.size), rng.uniform(-np.pi, np.pi, s_ref.size)
    ex, ey = r * np.cos(phi), r * np.sin(phi)
    ref = geometry.project_frame(pieces, s_ref, ex, ey)[1]
    scratch, stack = np.empty(2), np.empty((9, twin_kernel._STACK))
    got = np.array([twin_kernel._window_offset(ex[i], ey[i], w[8, i], geometry.WINDOW)
                    if w[0, i] == 0.0 else
                    twin_kernel._two_offset(ex[i], ey[i], w[:, i], geometry.WINDOW, scratch,
                                            stack)
                    for i in range(s_ref.size)])
    done = np.isfinite(got)  # nan: left to numpy (none here: the cuts decide every point)
    assert done.all()
    np.testing.assert_allclose(got[done], ref[done], rtol=1e-12, atol=1e-12)
    # the lanes' shortcut where the answer is a window's end (nan: the above decides)
    ends = twin_kernel._window_ends(w[8], geometry.WINDOW)
    lanes = np.array([twin_kernel._far_one(ex[i], ey[i], w[8, i], geometry.WINDOW, ends[:, i])
                      if w[0, i] == 0.0 else
                      twin_kernel._far_two(ex[i], ey[i], w[:, i], geometry.WINDOW)
                      for i in range(s_ref.size)])
    short = np.isfinite(lanes)
    assert 0.5 < short.mean() < done.mean()  # some nearest points are inside a window
    np.testing.assert_allclose(lanes[short], ref[short], rtol=1e-12, atol=1e-12)


def test_compiled_kernel_takes_the_road_roll(twin):
    """On a banked road the twin subtracts g sin(phi) from dv_y as the numpy kernel does
    (the roll is never ignored: the flat road's metrics differ)."""
    import dataclasses

    _, _, params, x0 = twin
    for banked in _setups(roll=lambda s: np.where(s > 100.0, 0.06, 0.0)):
        assert banked.gravity_roll is not None
        numpy_ = closedloop.closed_loop_metrics(banked, params, x0)
        numba_ = closedloop.closed_loop_metrics(banked, params, x0, kernel="numba")
        _agree(numpy_, numba_)
        level = closedloop.closed_loop_metrics(dataclasses.replace(banked, gravity_roll=None),
                                               params, x0, kernel="numba")
        assert np.all(np.abs(level.max_cross_track_error - numba_.max_cross_track_error)
                      > 1e-3)


def test_each_compiled_function_is_compiled_once(twin):
    """One specialisation per compiled function, whatever the caller passes (one car or a
    strided batch, lists): each compile costs the suite CPU on a fresh
    cache (CI). The Python-called loop functions have theirs; a function only compiled
    code calls has at most one (none when its callers came from numba's cache)."""
    from numba.core.registry import CPUDispatcher

    from lazyveh_ctrl.core import _closedloop_numba as twin_kernel

    closed, opened, params, x0 = twin
    for setup in (closed, opened):  # (the module's other tests: full batches, banked roads)
        for p, x in ((params[::3], x0[::3]), (params[0], list(x0[0]))):
            closedloop.closed_loop_metrics(setup, p, x, kernel="numba")
    compiled = {name: len(f.signatures) for name, f in vars(twin_kernel).items()
                if isinstance(f, CPUDispatcher)}
    assert len(compiled) >= 15
    loops = ("_first_stage", "_steps", "_sample", "_handed")
    assert {name: compiled[name] for name in loops} == dict.fromkeys(loops, 1)
    assert max(compiled.values()) == 1, compiled


def test_the_varying_speed_twin_is_compiled_once():
    """core/integrate_numba's loop has one specialisation for simulate's and simulate_path's
    calls (simulate hands it read-only speed and steer rows, simulate_path writeable ones:
    each kind was a compile of its own, 1.7 CPU-s on a fresh cache)."""
    from lazyveh_ctrl import maneuvers, simulate
    from lazyveh_ctrl.core import integrate_numba
    from lazyveh_ctrl.core.integrate import simulate_path

    ramp = maneuvers.chapter_speed_ramp(CAR)
    got = simulate(CAR, ramp, kernel="numba")
    t = np.asarray(got.time)[:101]
    v_x = 10.0 + 0.5 * t
    path = simulate_path(_cars(3, 2), t, v_x * np.array([[1.0], [1.1], [0.9]]),
                         0.01 * np.sin(t), np.zeros((3, 5)), kernel="numba")
    assert np.isfinite(path).all() and np.isfinite(got.outputs["v_y"]).all()
    assert len(integrate_numba._varying_batch.signatures) == 1
