"""sweep: records against individual follow_road calls, determinism, executors, bad input."""

import math
from concurrent.futures import ProcessPoolExecutor

import control as ct
import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, follow_road, maneuvers, roads, simulate, sweep
from lazyveh_ctrl.errors import InfeasibleRoadError, LazyVehError, OptionError
from lazyveh_ctrl.follow import FollowOptions
from lazyveh_ctrl.plant import lateral_plant
from lazyveh_ctrl.roads import Arc, Clothoid, Line, Road
from lazyveh_ctrl.robustness import FOLLOW_METRICS, SweepDefinitionError

CAR = Vehicle.from_preset("chapter")
#: Road 2's pieces (line, clothoids, arc at R = 100 m) on 125 m instead of 956 m: a batch
#: of the kernel costs per time step, and every sweep runs one per chunk. The metrics-only
#: mode on road 2 itself is tests/test_closedloop.py's.
ROAD = Road([Line(10.0), Clothoid(30.0, 0.0, 0.01), Arc(40.0, 0.01),
             Clothoid(30.0, 0.01, 0.0), Line(15.0)], name="road 2's pieces")
FOLLOW = {"road": ROAD, "v_x": 22.0, "law": "inverse", "feedback": "lqr"}
SPREAD = {"cornering_stiffness_front": 0.2, "cornering_stiffness_rear": 0.2, "mass": 0.1,
          "yaw_inertia": 0.1}
# The sweep runs the metrics-only mode of the one closed-loop kernel, follow_road its full
# mode: the same trajectories, measured on the fly by closed forms of the road (exact to
# about 1e-14 m) against afterwards by the exact projection. Round-off apart they agree.
TOL = dict.fromkeys(FOLLOW_METRICS, 1e-12)


def _assert_matches_follow_road(res, fields):
    for rec in res.records:
        plant = CAR.replace(**{f: rec[f] for f in fields})
        one = follow_road(CAR, ROAD, 22.0, law="inverse", feedback="lqr", plant=plant)
        for k in FOLLOW_METRICS:
            assert rec[k] == pytest.approx(getattr(one, k), abs=TOL[k]), k


@pytest.fixture(scope="module")
def mc_serial():
    return sweep("follow", CAR, spread=SPREAD, n=6, seed=7, chunk_size=4, **FOLLOW)


def test_grid_records_equal_individual_follow_road_calls():
    grid = {"cornering_stiffness_front": [60000.0, 72000.0],
            "cornering_stiffness_rear": [48000.0, 60000.0]}
    res = sweep("follow", CAR, grid=grid, **FOLLOW)
    assert [(r["cornering_stiffness_front"], r["cornering_stiffness_rear"])
            for r in res.records] == [(6e4, 4.8e4), (6e4, 6e4), (7.2e4, 4.8e4), (7.2e4, 6e4)]
    assert res.seed is None and res.parameters == tuple(grid)
    _assert_matches_follow_road(res, grid)


def test_monte_carlo_records_equal_individual_follow_road_calls(mc_serial):
    _assert_matches_follow_road(mc_serial, SPREAD)


def test_monte_carlo_draws_uniform_within_the_spread(mc_serial):
    u = np.random.default_rng(7).uniform(-1.0, 1.0, size=(6, 4))
    for k, f in enumerate(SPREAD):
        expected = getattr(CAR, f) * (1.0 + SPREAD[f] * u[:, k])
        np.testing.assert_allclose(mc_serial.column(f), expected, rtol=1e-15)


def test_kernel_and_follow_road_backend_agree(mc_serial):
    slow = sweep("follow", CAR, spread=SPREAD, n=6, seed=7, backend="follow_road", **FOLLOW)
    for a, b in zip(mc_serial.records, slow.records, strict=True):
        for k in FOLLOW_METRICS:
            assert a[k] == pytest.approx(b[k], abs=TOL[k]), k


def test_open_loop_goes_through_follow_road_batch():
    res = sweep("follow", CAR, grid={"cornering_stiffness_rear": [48000.0, 60000.0]},
                road=ROAD, v_x=22.0, law="inverse")
    batch = follow_road(CAR, ROAD, 22.0, law="inverse",
                        plant=[CAR.replace(cornering_stiffness_rear=c) for c in (4.8e4, 6e4)])
    np.testing.assert_array_equal(res.column("max_cross_track_error"),
                                  batch.max_cross_track_error)


def test_same_seed_same_result_across_chunks_and_processes(mc_serial):
    # each chunk costs one pass of the kernel's time loop: two chunks of 3 (mc_serial has
    # 4 + 2), then the same chunks in two worker processes, one each
    other_chunks = sweep("follow", CAR, spread=SPREAD, n=6, seed=7, chunk_size=3, **FOLLOW)
    with ProcessPoolExecutor(max_workers=2) as ex:
        pooled = sweep("follow", CAR, spread=SPREAD, n=6, seed=7, chunk_size=3, executor=ex,
                       **FOLLOW)
    assert other_chunks.records == mc_serial.records
    assert pooled.records == mc_serial.records
    different = sweep("follow", CAR, spread=SPREAD, n=6, seed=8, **FOLLOW)
    assert different.records != mc_serial.records


def test_summary_and_table(mc_serial):
    col = mc_serial.column("max_cross_track_error")
    s = mc_serial.summary["max_cross_track_error"]
    assert s["max"] == col.max() and s["mean"] == pytest.approx(col.mean())
    assert s["min"] <= s["p95"] <= s["max"]
    assert len(mc_serial) == 6
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pandas"):
            mc_serial.to_pandas()
    else:
        assert mc_serial.to_pandas().shape == (6, 4 + len(FOLLOW_METRICS))


def test_simulate_study_matches_simulate():
    # every metric against simulate() and, for the quasi-steady state, python-control's
    # DC gain of the state-space plant (an independent path from the closed form)
    man = maneuvers.chapter_steer_ramp(CAR)
    res = sweep("simulate", CAR, grid={"mass": [900.0, 1100.0]}, maneuver=man)
    v_x = 20.0  # maneuver 2 is at constant speed
    for rec in res.records:
        car = CAR.replace(mass=rec["mass"])
        resp = simulate(car, man)
        out = resp.outputs
        _, delta = man.inputs(resp.time)
        g = lateral_plant(car, v_x)
        gain = dict(zip(g.output_labels, np.ravel(ct.dcgain(g)), strict=True))
        expected = {
            "max_a_y": np.max(np.abs(out["a_y"])),
            "max_yaw_rate": np.max(np.abs(out["r"])),
            "max_side_slip": np.max(np.abs(out["beta"])),
            "final_X": resp.states["X"][-1], "final_Y": resp.states["Y"][-1],
            "final_psi": resp.states["psi"][-1],
            "max_qss_error_a_y": np.max(np.abs(out["a_y"] - gain["a_y"] * delta)),
            "max_qss_error_r": np.max(np.abs(out["r"] - gain["r"] * delta)),
        }
        for key, value in expected.items():
            assert rec[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
        # the steer ramp lags its steady state: the gap is real, not round-off
        assert rec["max_qss_error_a_y"] > 1e-3


def _count(vehicles, scale=1.0):
    return [{"mass_t": scale * v.mass / 1000.0} for v in vehicles]


def test_callable_study_gets_the_varied_cars():
    res = sweep(_count, CAR, grid={"mass": [800.0, 1200.0]}, scale=2.0)
    assert res.column("mass_t").tolist() == [1.6, 2.4]


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"spread": {"wheel_count": 0.1}, "n": 3}, "unknown parameter field"),
    ({"spread": {"mass": -0.1}, "n": 3}, r"\[0, 1\)"),
    ({"spread": {"mass": 1.5}, "n": 3}, r"\[0, 1\)"),
    ({"spread": {"mass": 0.1}, "n": 0}, "n must be"),
    ({"spread": {"mass": 0.1}}, "n must be"),
    ({"grid": {"mass": []}}, "non-empty"),
    ({"grid": {"mass": [-1.0]}}, "> 0"),
    ({"grid": {"mass": [1000.0]}, "spread": {"mass": 0.1}, "n": 2}, "exactly one"),
    ({}, "exactly one"),
    ({"spread": {"mass": 0.1}, "n": 2, "chunk_size": 0}, "chunk_size"),
])
def test_bad_definitions_raise(kwargs, match):
    with pytest.raises(SweepDefinitionError, match=match) as info:
        sweep("follow", CAR, **kwargs, **FOLLOW)
    assert isinstance(info.value, LazyVehError) and isinstance(info.value, ValueError)


def test_bad_study_and_keywords():
    with pytest.raises(SweepDefinitionError, match="study"):
        sweep("drive", CAR, grid={"mass": [1000.0]})
    with pytest.raises(TypeError, match="road"):
        sweep("follow", CAR, grid={"mass": [1000.0]}, v_x=22.0)
    with pytest.raises(TypeError, match="unknown"):
        sweep("follow", CAR, grid={"mass": [1000.0]}, colour="red", **FOLLOW)


def test_follow_metrics_are_the_kernels():
    import dataclasses

    from lazyveh_ctrl.core.closedloop import FollowMetrics

    assert FOLLOW_METRICS == tuple(f.name for f in dataclasses.fields(FollowMetrics))


def test_options_object_and_backends():
    base = sweep("follow", CAR, grid={"mass": [900.0, 1100.0]}, **FOLLOW)
    opts = FollowOptions(law="inverse", feedback="lqr")
    same = sweep("follow", CAR, grid={"mass": [900.0, 1100.0]}, road=ROAD, v_x=22.0,
                 options=opts)
    assert same.records == base.records
    # an option given twice must agree: the same value is accepted, another is refused
    again = sweep("follow", CAR, grid={"mass": [900.0, 1100.0]}, road=ROAD, v_x=22.0,
                  options=opts, law="inverse")
    assert again.records == base.records
    with pytest.raises(OptionError, match="follow option law = 'static' conflicts with "
                                          "options.law = 'inverse'"):
        sweep("follow", CAR, grid={"mass": [900.0]}, road=ROAD, v_x=22.0, options=opts,
              law="static")
    with pytest.raises(SweepDefinitionError, match="backend='kernel' runs the fast engine; "
                                                   "got engine='scipy'"):
        sweep("follow", CAR, grid={"mass": [900.0]}, backend="kernel", road=ROAD, v_x=22.0,
              law="inverse", engine="scipy")
    with pytest.raises(OptionError, match="backend must be one of 'auto', 'kernel', "
                                          "'follow_road'; got 'gpu'"):
        sweep("follow", CAR, grid={"mass": [900.0]}, backend="gpu", **FOLLOW)
    with pytest.raises(InfeasibleRoadError, match="pass check=False"):
        sweep("follow", CAR, grid={"mass": [900.0]}, road=ROAD, v_x=30.0, law="inverse")


def test_simulate_sweep_memory_does_not_grow_with_the_cars(monkeypatch):
    """Peak memory is one block's time series: 8 times the cars, about the same peak."""
    import tracemalloc

    from lazyveh_ctrl import Maneuver, robustness

    monkeypatch.setattr(robustness, "_SIMULATE_BLOCK", 8)
    m = Maneuver.from_breakpoints(v_x=[(0.0, 20.0)], delta=[(0, 0), (1, 0.02), (5, 0.02)])
    car = Vehicle.from_preset("chapter")
    peaks = []
    for n in (32, 256):
        tracemalloc.start()
        res = sweep("simulate", car, spread={"mass": 0.1}, n=n, seed=3, chunk_size=32,
                    maneuver=m)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        assert len(res) == n
    assert peaks[1] < 2.0 * peaks[0], peaks


# -- issue 18: memory before allocation; one diverging car --------------------------------------
def test_memory_before_allocation_everywhere_sweep_n():
    """sweep(..., n=10**12) and a 1e8-car grid are refused before any car is drawn."""
    import tracemalloc

    from lazyveh_ctrl.errors import ResultSizeError
    from lazyveh_ctrl.robustness import RECORD_ENTRY_BYTES

    car = Vehicle.from_preset("chapter")
    m = maneuvers.chapter_steer_ramp(car)
    tracemalloc.start()
    with pytest.raises(ResultSizeError, match=r"the sweep would hold 7.54e\+05 GiB \(1e\+12 cars "
                                              r"x 9 record entries x 90 B\), above the memory "
                                              r"limit errors.MAX_BYTES = 1 GiB"):
        sweep("simulate", car, spread={"mass": 0.1}, n=10**12, seed=1, maneuver=m)
    with pytest.raises(ResultSizeError, match=r"1e\+08 cars x 8 record entries"):
        sweep("follow", car, grid={"mass": [1e3] * 10**4, "a1": [1.0] * 10**4},
              road=roads.chapter_road_2(), v_x=22.0)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 10e6, peak
    assert 10**12 * 9 * RECORD_ENTRY_BYTES / 2**30 == pytest.approx(7.54e5, rel=1e-3)


def test_one_diverging_car_aborts_a_whole_sweep_simulate():
    """The sweep finishes: the cars above their critical speed (27.4 m/s at C_r = 3e4 N/rad)
    are marked with their index and reason and have nan metrics; the others are as alone."""
    import warnings

    from lazyveh_ctrl.errors import LazyVehWarning
    from lazyveh_ctrl.maneuvers import Maneuver

    car = Vehicle.from_preset("chapter")
    m = Maneuver([0.0, 1.0, 12.0], [40.0] * 3, [0.0, 0.01, 0.01], x0=np.zeros(5),
                 name="at 40 m/s")
    stiffness = [60000.0, 30000.0, 80000.0, 30000.0]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = sweep("simulate", car, grid={"cornering_stiffness_rear": stiffness}, maneuver=m,
                    chunk_size=3)
    assert len(res) == 4 and sorted(res.failures) == [1, 3]
    from lazyveh_ctrl.errors import DivergenceError

    with pytest.raises(DivergenceError) as alone:  # the car run alone says the same
        simulate(car.replace(cornering_stiffness_rear=3e4, name="alone"), m)
    assert str(alone.value) == "alone: at 40 m/s: " + res.failures[1]
    for i in (1, 3):
        assert res.failures[i].startswith("v_y passed 1000 m/s at t = 6.93 s"), res.failures[i]
        assert all(math.isnan(res[i][k]) for k in res.metrics)
    said = [str(w.message) for w in caught if issubclass(w.category, LazyVehWarning)]
    assert len(said) == 1 and "2 of 4 cars diverged" in said[0] and "car 1" in said[0]
    assert "failed=2" in repr(res)
    # the stable cars: the same numbers as simulate of each alone (the other path)
    for i in (0, 2):
        alone = simulate(car.replace(cornering_stiffness_rear=stiffness[i]), m)
        np.testing.assert_allclose(res[i]["max_a_y"], np.max(np.abs(alone.outputs["a_y"])),
                                   rtol=1e-12)
        np.testing.assert_allclose(res[i]["final_Y"], alone.outputs["Y"][-1], rtol=1e-12)
    assert res.summary["max_a_y"]["max"] == max(res[0]["max_a_y"], res[2]["max_a_y"])


# -- issue 19, item 3: open loop on the one kernel ------------------------------------------
# sweep(backend="kernel") runs an open loop at a constant speed on the closed-loop kernel with
# zero gain (follow.paths.open_loop_kernel), metrics only. Against today's open-loop path
# (follow_road, law static, no feedback: simulate's exact first-order hold, then
# track_errors) and against DOP853 at 1e-12 (tests/reference.py): RK4's truncation error.
OPEN_GRID = {"cornering_stiffness_rear": [45000.0, 55000.0]}
#: dt = 0.025 s (RK4 steps of 12.5 ms): 3.2e-9 measured against follow_road
OPEN = {"road": ROAD, "v_x": 22.0, "law": "static", "dt": 0.025}
OPEN_RTOL = 1e-8


def test_open_loop_sweep_on_the_kernel_matches_follow_road_and_dop853():
    from reference import piecewise_dop853

    from lazyveh_ctrl.core.closedloop import FollowMetrics, track_errors
    from lazyveh_ctrl.follow import prepare_follow

    res = sweep("follow", CAR, grid=OPEN_GRID, backend="kernel", **OPEN)
    chunked = sweep("follow", CAR, grid=OPEN_GRID, backend="kernel", chunk_size=1, **OPEN)
    assert chunked.records == res.records  # a car's record does not depend on its chunk
    plants = [CAR.replace(cornering_stiffness_rear=c)
              for c in OPEN_GRID["cornering_stiffness_rear"]]
    today = follow_road(CAR, ROAD, 22.0, law="static", dt=0.025, plant=plants)
    # the first car leaves the road by 10 m (far points: the exact projection), the second
    # stays within LOCAL_OFFSET_RANGE (the closed forms)
    assert res[0]["max_cross_track_error"] > 3.0 > res[1]["max_cross_track_error"]
    setup = prepare_follow(CAR, ROAD, 22.0, FollowOptions(law="static", dt=0.025))
    t, x0 = setup.timepts, setup.initial_states(np.array([p.params for p in plants]))
    for i, p in enumerate(plants):
        ref = piecewise_dop853(p.params, t, np.full(t.size, 22.0), setup.feedforward.delta,
                               x0[i])
        _, e, he = track_errors(ROAD.pieces, 22.0, t, ref[2], ref[3], ref[4])
        ay = today.response.outputs["a_y"][i]  # eq. (1.69) of today's states: the a_y peer
        peer = FollowMetrics.from_series(t, e, he, setup.feedforward.delta, ay)
        for k in FOLLOW_METRICS:
            got = res[i][k]
            assert got == pytest.approx(getattr(today.metrics, k)[i], rel=OPEN_RTOL,
                                        abs=1e-12), k
            assert got == pytest.approx(getattr(peer, k)[0], rel=OPEN_RTOL, abs=1e-12), k


def test_sweep_records_enforce_the_steer_limits_as_follow_road_does():
    """Issue 20: the steer limits bound the simulated actuator in ``sweep`` records too (they
    were enforced in ``follow_road`` only). The lane change's first half at 15 m/s asks for
    10.8-13.6 deg/s on these cars; a limit of 12.2 deg/s binds on three of six."""
    half = Road([Line(5.0), Clothoid(10.0, 0.0, 0.02), Clothoid(10.0, 0.02, 0.0)],
                name="half a lane change")
    spread = {"cornering_stiffness_front": 0.3, "cornering_stiffness_rear": 0.3}
    kw = {"road": half, "v_x": 15.0, "law": "inverse", "feedback": "lqr", "check": False}
    limit = math.radians(12.2)
    free = sweep("follow", CAR, spread=spread, n=6, seed=3, actuator_limits=False,
                 delta_rate_max=limit, **kw)
    res = sweep("follow", CAR, spread=spread, n=6, seed=3, delta_rate_max=limit, **kw)
    over = np.flatnonzero(free.column("max_delta_rate") > limit)
    assert free.limited == () and res.limited == tuple(over) and 0 < over.size < 6
    assert np.all(res.column("max_delta_rate") <= limit * (1 + 1e-9))
    plants = [CAR.replace(**{f: rec[f] for f in spread}) for rec in res.records]
    batch = follow_road(CAR, half, 15.0, law="inverse", feedback="lqr", check=False,
                        plant=plants, delta_rate_max=limit)
    assert batch.actuator_limits == "enforced"
    for k in FOLLOW_METRICS:
        np.testing.assert_allclose(res.column(k), getattr(batch, k), rtol=1e-12, atol=1e-13,
                                   err_msg=k)
    # the cars that stay inside the limit keep the record of the run without it, to the bit
    inside = np.setdiff1d(np.arange(6), over)
    for k in FOLLOW_METRICS:
        assert np.array_equal(res.column(k)[inside], free.column(k)[inside])
