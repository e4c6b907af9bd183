"""FollowResult: the one "left the road" rule and its plot."""

import dataclasses

import control as ct
import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, follow_road
from lazyveh_ctrl.errors import LazyVehError
from lazyveh_ctrl.follow import LANE_HALF_WIDTH, off_road
from lazyveh_ctrl.roads import Arc, Clothoid, Line, Road

CAR = Vehicle.from_preset("chapter")
#: A car with 3 % less rear cornering stiffness: open loop it drifts 3.9 m off the bend.
WORN = CAR.replace(cornering_stiffness_rear=0.97 * CAR.cornering_stiffness_rear, name="worn")
SHORT = Road([Line(20.0), Clothoid(60.0, 0.0, 0.01), Arc(80.0, 0.01),
              Clothoid(60.0, 0.01, 0.0), Line(30.0)], name="short")


@pytest.fixture(scope="module")
def batch():
    return follow_road(CAR, SHORT, 22.0, law="inverse", plant=[CAR, WORN])


def test_off_road_is_the_one_rule():
    e = np.array([0.0, -1.5, 2.0, 2.0 + 1e-12, -3.0, np.nan, np.inf])
    assert off_road(e).tolist() == [False, False, False, True, True, True, True]
    assert off_road(e, 1.5).tolist() == [False, False, True, True, True, True, True]
    assert LANE_HALF_WIDTH == 2.0
    with pytest.raises(LazyVehError, match="lane_half_width must be finite and > 0 m"):
        off_road(e, 0.0)


def test_left_road_and_departure_follow_the_series(batch):
    e = np.abs(batch.cross_track_error)
    peak = e.max(axis=1)
    assert peak[0] < 0.05 < peak[1]  # the nominal car stays close, the worn one drifts
    w = 0.5 * (peak[0] + peak[1])
    left = batch.left_road(w)
    assert isinstance(left, np.ndarray) and left.tolist() == [False, True]
    first = batch.departure(w)
    assert first[0] is None and e[1, first[1]] > w and np.all(e[1, :first[1]] <= w)
    assert batch.left_road().tolist() == [False, True]  # the library's 2 m lane
    assert batch.left_road(10.0).tolist() == [False, False]
    one = follow_road(CAR, SHORT, 22.0, law="inverse", plant=WORN)
    assert one.left_road(w) is True and one.departure(w) == first[1]
    assert one.left_road(10.0) is False and one.departure(10.0) is None
    # a run that diverged (a nan in the series) has left the road
    y = np.array(one.response.y)
    y[one.response.output_labels.index("cross_track_error"), -1] = np.nan
    nan_run = dataclasses.replace(one, response=ct.TimeResponseData(
        one.time, y, one.response.x, one.response.u, issiso=False,
        output_labels=one.response.output_labels))
    assert nan_run.left_road(10.0) is True and nan_run.departure(10.0) == one.time.size - 1


def test_plot_draws_the_result(batch):
    res = follow_road(CAR, SHORT, 22.0, law="inverse", plant=WORN)
    out = res.plot()
    path = out.artists["path"][0]
    np.testing.assert_array_equal(path.get_xdata(), res.response.outputs["X"])
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    assert res.plot(ax=ax, icr=False).figure is fig
    plt.close("all")


def test_failure_level_uses_the_rule():
    from lazyveh_ctrl.failure import failure_level

    fl = failure_level(CAR, SHORT, [22.0], plant=WORN, law="inverse", lane_half_width=0.1,
                       dt=0.05)
    res = follow_road(CAR, SHORT, 22.0, law="inverse", plant=WORN, check=False, dt=0.05)
    assert res.left_road(0.1) and not res.left_road(10.0)
    assert fl.failed_at == 22.0 and fl.on_road_up_to == 0.0
    assert fl.max_cross_track_error[0] == res.max_cross_track_error


@pytest.mark.parametrize("kw", [dict(law="static"), dict(law="preview", lag="yaw"),
                                dict(law="inverse", feedback="lqr"),
                                dict(law="static", s_source="projection", feedback="lqr")])
def test_one_follow_road_call_validates_the_speed_once(monkeypatch, kw):
    from lazyveh_ctrl import plant

    seen = []
    validate = plant._validate_speed

    def counting(v_x, name, single):
        seen.append(v_x)
        return validate(v_x, name, single)

    monkeypatch.setattr(plant, "_validate_speed", counting)
    # at dt = 0.05 s: the validations counted do not depend on the grid
    res = follow_road(CAR, SHORT, 21.3, plant=[CAR, WORN], dt=0.05, **kw)
    assert seen == [21.3]
    # check_speed is called on the way down (steering, plant, feasibility), and checks
    # nothing there; outside a follow_road call it checks again
    assert res.feasibility.feasible
    with pytest.raises(LazyVehError, match="v_x must be finite, between 0.001 and 1000 m/s"):
        follow_road(CAR, SHORT, 1e4)
    assert seen == [21.3, 1e4]
    plant.check_speed(20.0)
    assert seen == [21.3, 1e4, 20.0]


def test_along_a_profile_the_profile_validated_its_speeds(monkeypatch):
    from lazyveh_ctrl import plant, speed_profile

    prof = speed_profile.table([0.0, 100.0, SHORT.length], [15.0, 18.0, 16.0])
    seen = []
    validate = plant._validate_speed
    monkeypatch.setattr(plant, "_validate_speed",
                        lambda v, name, single: seen.append(name) or validate(v, name, single))
    follow_road(CAR, SHORT, prof, law="inverse", feedback="lqr", dt=0.05)
    assert seen == []


def test_failure_level_moved_to_the_studies_and_is_still_found_in_follow():
    import lazyveh_ctrl
    from lazyveh_ctrl import failure, follow

    for name in ("failure_level", "FailureLevel", "FAILURE_KINDS"):
        with pytest.warns(DeprecationWarning, match=f"follow.{name} moved to "
                                                    f"lazyveh_ctrl.failure.{name}"):
            assert getattr(follow, name) is getattr(failure, name)
    assert lazyveh_ctrl.failure_level is failure.failure_level
    with pytest.raises(AttributeError, match="has no attribute 'colour'"):
        follow.colour  # noqa: B018
