"""Speed profiles: knots, exact travel times, and the limit profile."""

import contextlib
import os
import signal

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from lazyveh_ctrl import Vehicle, roads, speed_profile
from lazyveh_ctrl.errors import (
    CriticalSpeedError,
    OperatingPointError,
    OptionError,
    SpeedProfileError,
)
from lazyveh_ctrl.speed_profile import SpeedProfile

CAR = Vehicle.from_preset("chapter")
LIMITS = {"a_y_max": 4.0, "a_x_min": -3.0, "a_x_max": 2.0, "v_x_max": 30.0}


@pytest.fixture(scope="module", params=["chapter-road-1", "chapter-road-2", "s-curve"])
def road_and_profile(request):
    road = roads.Road.from_preset(request.param)
    return road, speed_profile.limit(CAR, road, **LIMITS)


def test_limit_holds_every_limit_to_one_percent(road_and_profile):
    road, prof = road_and_profile
    s = np.linspace(0.0, road.length, 400_001)  # far finer than the knots
    v = prof(s)
    a_y = v**2 * np.abs(road.evaluate(s).kappa)
    assert a_y.max() <= LIMITS["a_y_max"] * (1 + 1e-12)  # everywhere, not only at knots
    assert a_y.max() >= 0.999 * LIMITS["a_y_max"]
    a_x = prof.acceleration(s[:-1])
    assert a_x.min() >= 1.01 * LIMITS["a_x_min"] and a_x.max() <= 1.01 * LIMITS["a_x_max"]
    assert v.max() <= LIMITS["v_x_max"] * (1 + 1e-12)


def test_limit_is_the_fastest(road_and_profile):
    """At every knot one limit is active: speed, lateral, or the acceleration of a piece."""
    road, prof = road_and_profile
    s, v = prof.s, prof.v_x
    kappa = np.abs(road.evaluate(s).kappa)
    a = (v[1:] ** 2 - v[:-1] ** 2) / (2 * np.diff(s))
    tight = np.isclose(v, LIMITS["v_x_max"], rtol=1e-9)
    # the lateral limit of a knot is the sharpest curvature of the two pieces that meet there
    kbar = np.maximum(kappa, np.maximum(np.append(kappa[1:], 0), np.append(0, kappa[:-1])))
    tight |= np.isclose(v**2 * kbar, LIMITS["a_y_max"], rtol=1e-6)
    tight[1:] |= np.isclose(a, LIMITS["a_x_max"], rtol=1e-6)   # arrived accelerating fully
    tight[:-1] |= np.isclose(a, LIMITS["a_x_min"], rtol=1e-6)  # leaving braking fully
    join = np.isin(s, road.joins)  # a join is limited by the sharper side
    assert np.all(tight | join)


def test_road_2_reaches_the_top_speed_on_its_straights():
    road = roads.chapter_road_2()
    prof = speed_profile.limit(CAR, road, **LIMITS)
    assert prof(0.0) == pytest.approx(LIMITS["v_x_max"])
    assert prof.v_x.min() == pytest.approx(np.sqrt(LIMITS["a_y_max"] * 100.0), rel=1e-6)


@pytest.mark.parametrize("interpolation", ["linear", "constant-acceleration"])
def test_travel_time_is_exact(interpolation):
    prof = SpeedProfile([0.0, 50.0, 120.0, 200.0], [10.0, 20.0, 20.0, 8.0], interpolation)
    for s_end in (30.0, 120.0, 200.0):
        ref, _ = quad(lambda x: 1.0 / float(prof(x)), 0.0, s_end, points=[50.0, 120.0],
                      epsabs=1e-13, epsrel=1e-13)
        assert float(prof.time(s_end)) == pytest.approx(ref, rel=1e-11)
    # ds/dt = v(s): the arc length of the reference point against solve_ivp.
    total = float(prof.time(200.0))
    t = np.linspace(0.0, total, 41)
    sol = solve_ivp(lambda _, x: [float(prof(min(x[0], 200.0)))], (0.0, total), [0.0],
                    t_eval=t, rtol=1e-12, atol=1e-12, method="DOP853")
    np.testing.assert_allclose(prof.arc_length(t), sol.y[0], atol=1e-7)
    np.testing.assert_allclose(prof.time(prof.arc_length(t)), t, atol=1e-9)


def test_constant_and_table():
    prof = speed_profile.constant(22.0)
    assert float(prof(955.0)) == 22.0 and float(prof.acceleration(10.0)) == 0.0
    assert float(prof.time(220.0)) == pytest.approx(10.0, rel=1e-15)
    tab = speed_profile.table([0.0, 100.0], [10.0, 20.0])
    assert float(tab(50.0)) == 15.0
    assert float(tab.acceleration(50.0)) == pytest.approx(15.0 * 0.1)


@pytest.mark.parametrize(("make", "error", "words"), [
    (lambda: SpeedProfile([0.0, 10.0], [10.0, 0.0]), OperatingPointError, "v_x must be finite"),
    (lambda: SpeedProfile([0.0, 10.0], [10.0, np.nan]), SpeedProfileError, "finite"),
    (lambda: SpeedProfile([0.0, 10.0, 10.0], [1.0, 2.0, 3.0]), SpeedProfileError,
     "strictly increasing"),
    (lambda: SpeedProfile([5.0, 10.0], [1.0, 2.0]), SpeedProfileError, "start at 0 m"),
    (lambda: SpeedProfile([0.0, 10.0], [1.0, 2.0, 3.0]), SpeedProfileError, "same number"),
    (lambda: SpeedProfile([0.0, 10.0], [1.0, 2.0], "cubic"), OptionError, "interpolation"),
    (lambda: speed_profile.limit(CAR, roads.chapter_road_1(), **dict(LIMITS, a_x_min=3.0)),
     SpeedProfileError, "a_x_min must be finite and < 0"),
    (lambda: speed_profile.limit(CAR, roads.chapter_road_1(), **dict(LIMITS, a_x_max=-2.0)),
     SpeedProfileError, "a_x_max must be finite and > 0"),
    (lambda: speed_profile.limit(CAR, roads.chapter_road_1(), **dict(LIMITS, a_y_max=0.0)),
     SpeedProfileError, "a_y_max must be finite and > 0"),
    (lambda: speed_profile.limit(Vehicle.from_preset("oversteer-demo"), roads.chapter_road_1(),
                                 **LIMITS), CriticalSpeedError,
     "v_x_max must be below the critical speed 27.3861"),
])
def test_bad_profiles_are_refused(make, error, words):
    with pytest.raises(error, match=words):
        make()


def test_a_profile_shorter_than_the_road_is_refused():
    road = roads.chapter_road_2()
    with pytest.raises(SpeedProfileError, match=r"covers 100 m, shorter than the road"):
        speed_profile.table([0.0, 100.0], [10.0, 10.0]).check_covers(road)
    speed_profile.constant(20.0).check_covers(road)


def test_profile_file(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('[profile]\ns = [0.0, 100.0, 1000.0]\nv_x = [15.0, 20.0, 20.0]\n')
    prof = SpeedProfile.from_toml(path)
    assert prof.name == "p" and prof.interpolation == "linear"
    assert float(prof(50.0)) == 17.5
    path.write_text('[profile]\ns = [0.0, 100.0]\nspeed = [1.0, 2.0]\n')
    with pytest.raises(SpeedProfileError, match=r"p.toml: unknown key\(s\) \['speed'\]"):
        SpeedProfile.from_toml(path)
    path.write_text('[profile]\ns = [0.0, 100.0]\nv_x = [15.0, -1.0]\n')
    with pytest.raises(OperatingPointError, match="p.toml: v_x must be finite"):
        SpeedProfile.from_toml(path)


# -- issue 18: profile files are read as every other file is --------------------------
class _Hung(Exception):  # not an OSError, which the loaders would turn into a message
    pass


@contextlib.contextmanager
def _at_most(seconds):
    """Raise _Hung if the block takes longer (a FIFO read blocks forever)."""
    def expire(signum, frame):
        raise _Hung(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def test_a_fifo_given_as_speed_profile_hangs(tmp_path, capsys):
    """Refused as not a regular file, at once: by the library and by the CLI."""
    from lazyveh_ctrl.cli import main

    fifo = tmp_path / "p.toml"
    os.mkfifo(fifo)
    with _at_most(2.0), pytest.raises(SpeedProfileError, match="is not a regular file"):
        SpeedProfile.from_toml(fifo)
    with _at_most(2.0):
        code = main(["road", "check", "chapter-road-2", "--speed-profile", str(fifo)])
    err = capsys.readouterr().err
    assert code == 2 and err.splitlines() == [
        f"lazyveh-ctrl: error: speed profile file {str(fifo)!r} is not a regular file"]


def test_speed_profile_dev_zero_reads_until_memory_runs_out(tmp_path):
    """/dev/zero is refused before it is opened, and a file above the 16 MiB cap unread."""
    from lazyveh_ctrl.errors import MAX_FILE_BYTES

    with pytest.raises(SpeedProfileError, match="'/dev/zero' is not a regular file"):
        SpeedProfile.from_toml("/dev/zero")
    big = tmp_path / "big.toml"
    with open(big, "wb") as fh:  # sparse: no 16 MiB written
        fh.truncate(MAX_FILE_BYTES + 1)
    with pytest.raises(SpeedProfileError, match=f"has {MAX_FILE_BYTES + 1:,} bytes, above"):
        SpeedProfile.from_toml(big)


@pytest.mark.parametrize(("text", "words"), [
    ('s = ["0", "800"]\nv_x = [20.0, 20.0]', r"s must be numbers in m, got \['0', '800'\]"),
    ("s = [0.0, 800.0]\nv_x = [true, true]", r"v_x must be numbers in m/s, got \[True, True\]"),
    ("s = [0.0, 800.0]\nv_x = [20.0, [20.0]]", r"v_x must be numbers in m/s"),
])
def test_profile_files_accept_wrong_types(tmp_path, text, words):
    """Strings and booleans are refused, in a file and in the constructor, as elsewhere."""
    path = tmp_path / "p.toml"
    path.write_text(f"[profile]\n{text}\n")
    with pytest.raises(SpeedProfileError, match=f"p.toml: {words}"):
        SpeedProfile.from_toml(path)
    with pytest.raises(SpeedProfileError, match=f"^{words}"):
        SpeedProfile(["0", "800"] if '"0"' in text else [0.0, 800.0],
                     [True, True] if "true" in text else [20.0, [20.0]])
