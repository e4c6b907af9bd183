"""The plotting layer: one result type, ax= everywhere, plots of data objects."""

import control as ct
import matplotlib.pyplot as plt
import numpy as np
import pytest

from lazyveh_ctrl import LateralPlantFamily, Vehicle, handling, steady_state_gains
from lazyveh_ctrl.errors import OptionError
from lazyveh_ctrl.plotting import (
    plot_bode_family,
    plot_pole_locus,
    plot_steady_state_responses,
)
from lazyveh_ctrl.plotting.base import PlotResult, drawable_icr

CAR = Vehicle.from_preset("chapter")


def test_pole_locus_of_a_family_draws_its_poles():
    fam = LateralPlantFamily(CAR, [5.0, 10.0, 20.0])
    res = plot_pole_locus(fam)
    assert isinstance(res, PlotResult) and res.ax is res.axes
    drawn = res.artists["locus"].get_offsets()
    poles = fam.poles().ravel()
    np.testing.assert_allclose(drawn[:, 0], poles.real)
    np.testing.assert_allclose(drawn[:, 1], poles.imag)
    # ... and they are python-control's poles of each plant.
    ref = np.concatenate([np.sort_complex(sys.poles()) for sys in fam])
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(ref), rtol=1e-12)


def test_steady_state_responses_into_given_axes():
    fig, axes = plt.subplots(2, 1)
    v = np.linspace(2.0, 30.0, 15)
    res = plot_steady_state_responses(handling(CAR), v_x=v, outputs=("r", "kappa"), axes=axes)
    assert res.figure is fig and res.axes[0, 0] is axes[0]
    np.testing.assert_allclose(res.artists["kappa"].get_ydata(),
                               steady_state_gains(CAR, v, output="kappa"))
    # The tangent speed (15 m/s, S_beta = 0) is marked.
    labels = [line.get_label() for line in axes[0].get_lines()]
    assert "tangent 15.00 m/s" in labels


def test_bode_family_into_given_axes_matches_evalfr():
    fig, axes = plt.subplots(2, 1, squeeze=False)
    fam = LateralPlantFamily(CAR, [10.0, 25.0])
    omega = np.geomspace(0.5, 50.0, 40)
    res = plot_bode_family(fam, output="a_y", omega=omega, ax=axes)
    assert res.figure is fig
    mag = axes[0, 0].get_lines()[1].get_ydata()  # the 25 m/s trace
    ref = np.abs([ct.evalfr(fam[1]["a_y", "delta"], 1j * w) for w in omega])
    np.testing.assert_allclose(mag, ref, rtol=1e-10)


def test_drawable_icr_hides_straights_and_gentle_turns():
    x, y = drawable_icr([1.0, np.inf, 3.0, 4.0], [1.0, 2.0, 3.0, 4.0],
                        [0.01, 0.0, 0.0005, -0.002], 0.01)
    np.testing.assert_array_equal(np.isnan(x), [False, True, True, False])
    assert x[3] == 4.0 and np.isnan(y[1])


@pytest.mark.parametrize("bad", ["a_yy", "delta"])
def test_bode_family_names_a_plant_output(bad):
    with pytest.raises(OptionError, match="output must be one of 'v_y', 'r', 'beta'"):
        plot_bode_family(CAR, output=bad)


def test_speed_profile_plot_draws_the_profile_and_its_limit():
    from lazyveh_ctrl import roads, speed_profile
    from lazyveh_ctrl.plotting import plot_speed_profile

    road = roads.chapter_road_2()
    prof = speed_profile.limit(CAR, road, a_y_max=4.0, a_x_min=-3.0, a_x_max=2.0, v_max=30.0)
    res = plot_speed_profile(prof, road, a_y_max=4.0)
    s, v = res.artists["v_x"][0].get_data()
    np.testing.assert_allclose(v, prof(s))
    _, a_y = res.artists["a_y"][0].get_data()
    assert a_y.max() <= 4.0 * 1.01 and a_y.max() > 3.9  # the profile rides the limit
    assert res.axes[0].get_ylabel() == "$v_x$ [m/s]"


def test_cross_track_error_stops_where_the_car_left_the_road():
    from types import SimpleNamespace

    from lazyveh_ctrl.plotting import plot_cross_track_error

    s = np.linspace(0.0, 100.0, 101)
    e = np.where(s < 40.0, 0.01 * s, 0.4 * (s - 40.0) + 0.4)  # leaves +-2 m at s = 44
    run = SimpleNamespace(cross_track_error=e, s=s, law="static", feedback=None)
    res = plot_cross_track_error([run], lane_half_width=2.0)
    x, y = res.artists["errors"][0].get_data()
    assert x[-1] == 45.0 and abs(y[-1]) > 2.0 and np.all(np.abs(y[:-1]) <= 2.0)
    assert "left the road at s = 45 m" in res.artists["errors"][0].get_label()
    assert len(res.artists["left_road"]) == 1
