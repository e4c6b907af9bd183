"""Where laziness ends: the laziness limit of a vehicle on a saturating tire."""

import json
import math

import matplotlib.pyplot as plt
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import root

from lazyveh_ctrl import Vehicle, maneuvers, simulate, steady_state_gains
from lazyveh_ctrl.core.model import GRAVITY
from lazyveh_ctrl.errors import (
    NoSteadyStateError,
    OperatingPointError,
    OptionError,
    VehicleParameterError,
)
from lazyveh_ctrl.laziness import (
    LIMIT_LEVELS,
    QSS_PREDICTIONS,
    laziness_limit,
    qss_response,
)
from lazyveh_ctrl.maneuvers import Maneuver
from lazyveh_ctrl.nonlinear import nonlinear_rhs, nonlinear_steady_state
from lazyveh_ctrl.plotting import plot_laziness_limit
from lazyveh_ctrl.tires import Tire, axle_forces

MU = 0.9


@pytest.fixture(scope="module")
def fiala_steer():
    """The chapter car on the Fiala tire, steer ramps at the default levels (one run)."""
    return laziness_limit(Vehicle.from_preset("chapter"), tire="fiala", mu=MU)


# -- the linear tire: the control case without a limit ----------------------------------------

@pytest.mark.parametrize("kind", ["steer", "speed"])
def test_linear_tire_error_does_not_depend_on_the_level(kind):
    """Plant and predictions are linear in the steer scale: e(level) is one number."""
    car = Vehicle.from_preset("chapter")
    lim = laziness_limit(car, tire="linear", mu=MU, kind=kind, levels=[0.1, 0.5, 0.95])
    assert lim.limit_basis == "mu g" and lim.a_y_limit == pytest.approx(MU * GRAVITY, rel=1e-15)
    for pred in QSS_PREDICTIONS:
        for name in lim.outputs:
            e = lim.errors[pred][name]
            assert np.ptp(e) <= 1e-9 * e[0], (pred, name, e)
    # the nonlinear steady state of the linear law is the S-gain one
    for name in lim.outputs:
        np.testing.assert_allclose(lim.errors["nonlinear"][name], lim.errors["linear"][name],
                                   rtol=1e-12)
    # a level-independent error never crosses inside the sweep: below a threshold it is
    # 'never' (inf), above it 'from_start' -- for the chapter car r stays under 5 % and
    # v_y starts above 10 % (the v_y lag of Sect. 1.3.1)
    e_r, e_vy = lim.errors["linear"]["r"][0], lim.errors["linear"]["v_y"][0]
    assert e_r < 0.05 and e_vy > 0.10
    for th in lim.thresholds:
        never = lim.crossing("linear", th, "r")
        assert never.status == "never" and math.isinf(never.level) and math.isinf(never.a_y)
        start = lim.crossing("linear", th, "v_y")
        assert start.status == "from_start" and start.level == 0.1


def test_linear_tire_error_against_the_fast_engine():
    """Independent path: the linear fast engine and qss_response on the scaled maneuver."""
    car = Vehicle.from_preset("chapter")
    lim = laziness_limit(car, tire="linear", mu=MU, levels=[0.3, 0.6])
    recipe = maneuvers.chapter_steer_ramp(car)                     # eqs. (1.74)-(1.75)
    delta_1 = 0.6 * MU * GRAVITY / float(steady_state_gains(car, 20.0, "a_y"))
    assert lim.delta[1] == pytest.approx(delta_1, rel=1e-12)
    scaled = Maneuver(recipe.time, recipe.v_x, recipe.delta * delta_1 / recipe.delta[-1])
    resp = simulate(car, scaled, engine="fast")
    qss = qss_response(car, scaled, timepts=resp.time)
    for name in lim.outputs:
        y = resp.outputs[name]
        expected = np.max(np.abs(y - qss.outputs[name])) / np.max(np.abs(y))
        assert lim.errors["linear"][name][1] == pytest.approx(expected, rel=1e-7), name


# -- the saturating tires ----------------------------------------------------------------------

def test_small_slip_limit_on_the_fiala_tire():
    r"""At a low level both predictions have the linear tire's error.

    Tolerance: by the triangle inequality :math:`|e_{lin} - e_{nl}| \le \max_t|y_{lin} -
    y_{nl}|/\max_t|y|`, and in the small-slip limit the Fiala steady state at a given
    steer falls short of the linear one by :math:`\epsilon = (\ell/3)\,Kv^2/(1 + Kv^2)`
    (relative, for r and a_y; both axles run at the force fraction :math:`\ell` of
    their peak, where the Fiala slip is :math:`(1 + \ell/3)` times the linear slip). So
    :math:`|e_{lin} - e_{nl}| \le 1.1\,\epsilon` at level :math:`\ell` (10 % for the
    :math:`O(\ell^2)` terms and the ratio of the peaks).
    """
    car = Vehicle.from_preset("chapter")
    levels = [0.01, 0.02]
    lim = laziness_limit(car, tire="fiala", mu=MU, levels=levels)
    linear_tire = laziness_limit(car, tire="linear", mu=MU, levels=levels)
    kv2 = car.stability_factor * 20.0**2
    eps = np.array(levels) / 3 * kv2 / (1 + kv2)
    # the expansion itself, on the steady state at the steer of the last level
    ss = nonlinear_steady_state(lim.vehicle, 20.0, lim.delta)
    short = 1 - ss.a_y / (float(steady_state_gains(car, 20.0, "a_y")) * lim.delta)
    np.testing.assert_allclose(short / eps, 1.0, atol=0.01)
    for name in ("r", "a_y"):
        gap = np.abs(lim.errors["linear"][name] - lim.errors["nonlinear"][name])
        assert np.all(gap <= 1.1 * eps), (name, gap, eps)
        for pred in QSS_PREDICTIONS:
            np.testing.assert_allclose(lim.errors[pred][name], linear_tire.errors[pred][name],
                                       rtol=0, atol=1.1 * eps[-1])
    # and the saturating tire does show: the linear prediction is worse than on the
    # linear tire, and more so at the higher level
    gap_r = lim.errors["linear"]["r"] - linear_tire.errors["linear"]["r"]
    assert 0 < gap_r[0] < gap_r[1]


def test_crossings_are_monotone_and_interpolated(fiala_steer):
    lim = fiala_steer
    assert lim.a_y_limit == pytest.approx(MU * GRAVITY, rel=5e-3)        # mu g, static loads
    np.testing.assert_array_equal(lim.levels, LIMIT_LEVELS)
    crossed = 0
    for pred in QSS_PREDICTIONS:
        for name in lim.outputs + ("worst",):
            low, high = (lim.crossing(pred, th, name) for th in lim.thresholds)
            assert low.level <= high.level, (pred, name, low, high)
            for c in (low, high):
                e = lim.errors[pred][name]
                if c.status != "crossed":
                    continue
                crossed += 1
                k = int(np.searchsorted(lim.levels, c.level))
                assert e[k - 1] < c.threshold <= e[k]
                np.testing.assert_allclose(np.interp(c.level, lim.levels[k - 1:k + 1],
                                                     e[k - 1:k + 1]), c.threshold, rtol=1e-12)
                assert c.a_y == pytest.approx(c.level * lim.a_y_limit, rel=1e-15)
    assert crossed >= 4
    # the worst signal is the largest error of the signals
    np.testing.assert_array_equal(
        lim.errors["linear"]["worst"],
        np.max([lim.errors["linear"][n] for n in lim.outputs], axis=0))
    # the linear prediction degrades with the level; the nonlinear one is better everywhere
    # above the lowest levels for r, the signal the tire's saturation acts on first
    assert np.all(np.diff(lim.errors["linear"]["r"]) > 0)
    assert np.all(lim.errors["nonlinear"]["r"] < lim.errors["linear"]["r"])


def test_one_level_against_an_independent_solve_ivp_run():
    """A separate solve_ivp of nonlinear_rhs and root-solved steady states, level 0.8."""
    car = Vehicle.from_preset("chapter")
    fiala = car.replace(tire=Tire("fiala", mu=MU))
    lim = laziness_limit(fiala, levels=[0.5, 0.8], outputs=("r", "v_y", "beta", "a_y"))
    # the maneuver from the chapter's recipe, eqs. (1.74)-(1.75), scaled to the level
    t_1 = 4.91 / float(steady_state_gains(car, 20.0, "a_y")) / math.radians(1.0)
    delta_1 = nonlinear_steady_state(fiala, 20.0, a_y=0.8 * lim.a_y_limit).delta
    assert lim.delta[1] == pytest.approx(delta_1, rel=1e-12)
    t = np.union1d(np.arange(0.0, t_1 + 5.0, 0.01), [t_1, t_1 + 5.0])
    t = t[np.concatenate([[True], np.diff(t) > 1e-9])]
    delta = np.interp(t, [0.0, t_1, t_1 + 5.0], [0.0, delta_1, delta_1])
    law, p = fiala.tire.law_params(), fiala.params

    def rhs(time, x):
        d = np.interp(time, [0.0, t_1, t_1 + 5.0], [0.0, delta_1, delta_1])
        return nonlinear_rhs("fiala", p, law, [x[0], x[1], 0.0, 0.0, 0.0], 20.0, d)[:2]

    ramp = t <= t_1 + 1e-12
    y = np.empty((2, t.size))
    first = solve_ivp(rhs, (0.0, t_1), [0.0, 0.0], method="LSODA", t_eval=t[ramp],
                      rtol=1e-11, atol=1e-13)
    second = solve_ivp(rhs, (t_1, t[-1]), first.y[:, -1], method="LSODA",
                       t_eval=t[~ramp], rtol=1e-11, atol=1e-13)
    y[:, ramp], y[:, ~ramp] = first.y, second.y
    v_y, r = y
    slips = np.stack([(v_y + p[1] * r) / 20.0 - delta, (v_y - p[2] * r) / 20.0], axis=-1)
    forces = axle_forces("fiala", p, slips, **law)
    signal = {"v_y": v_y, "r": r, "beta": v_y / 20.0, "a_y": forces.sum(axis=-1) / p[0]}
    # the steady state at each instant by a root solve of the right-hand side
    ss = np.zeros((2, t.size))
    guess = np.zeros(2)
    gains = steady_state_gains(car, 20.0)
    for k, d in enumerate(delta):
        if d == 0.0:
            continue
        if k and d == delta[k - 1]:                  # the hold: the same steady state
            ss[:, k] = ss[:, k - 1]
            continue
        sol = root(lambda x, d=d: nonlinear_rhs("fiala", p, law, [x[0], x[1], 0, 0, 0],
                                                20.0, d)[:2],
                   guess if guess.any() else gains[:2] * d, tol=1e-13)
        assert np.max(np.abs(sol.fun)) < 1e-11    # m/s^2, rad/s^2: an equilibrium
        ss[:, k] = guess = sol.x
    f_ss = axle_forces("fiala", p, np.stack([(ss[0] + p[1] * ss[1]) / 20.0 - delta,
                                             (ss[0] - p[2] * ss[1]) / 20.0], axis=-1), **law)
    qss = {"nonlinear": {"v_y": ss[0], "r": ss[1], "beta": ss[0] / 20.0,
                         "a_y": f_ss.sum(axis=-1) / p[0]},
           "linear": {n: gains[i] * delta for n, i in (("v_y", 0), ("r", 1), ("beta", 2),
                                                     ("a_y", 3))}}
    for pred in QSS_PREDICTIONS:
        for name in lim.outputs:
            expected = np.max(np.abs(signal[name] - qss[pred][name])) / np.max(
                np.abs(signal[name]))
            # reached: 1e-11 (the integrators' tolerances)
            assert lim.errors[pred][name][1] == pytest.approx(expected, rel=1e-8), (
                pred, name)


@pytest.mark.parametrize("kind", ["steer", "speed"])
def test_pacejka_plant_and_its_limit(kind):
    """The Magic Formula plant (CommonRoad's shape) runs; its limit is mu g."""
    shape = dict(C_front=1.3507, E_front=-0.0074722, C_rear=1.3507, E_rear=-0.0074722)
    car = Vehicle.from_preset("bmw-5-series").replace(tire=Tire("pacejka", mu=MU, **shape))
    lim = laziness_limit(car, kind=kind, levels=[0.2, 0.6, 0.9])
    assert lim.a_y_limit == pytest.approx(MU * GRAVITY, rel=1e-12)
    assert lim.vehicle.tire == car.tire and lim.mu == MU
    # the nonlinear steady state at v_ref reproduces the level it was set for
    ss = nonlinear_steady_state(lim.vehicle, lim.v_ref, lim.delta)
    np.testing.assert_allclose(ss.a_y, lim.a_y, rtol=1e-10)
    assert np.all(np.diff(lim.errors["linear"]["r"]) > 0)


# -- no silent NaN: levels without a steady state ---------------------------------------------

def test_levels_beyond_the_fold_raise():
    demo = Vehicle.from_preset("oversteer-demo")
    with pytest.raises(NoSteadyStateError, match=r"level 0\.\d+ .* turns unstable .* give "
                                                 r"levels below 0\.\d+"):
        laziness_limit(demo, tire="fiala", mu=MU)
    # below the fold it runs, and every error is a number
    lim = laziness_limit(demo, tire="fiala", mu=MU, levels=[0.1, 0.2])
    assert all(np.all(np.isfinite(e)) for by in lim.errors.values() for e in by.values())


@pytest.mark.parametrize(("kwargs", "error", "pattern"), [
    ({"levels": [0.5, 1.0]}, OperatingPointError, r"each > 0 and < 1 \[-\] .* got 1\.0"),
    ({"levels": [0.5]}, OperatingPointError, "at least 2"),
    ({"levels": [0.6, 0.3]}, OperatingPointError, "strictly increasing"),
    ({"levels": "0.5"}, OperatingPointError, "levels must be"),
    ({"thresholds": [0.1, 0.05]}, OperatingPointError, "thresholds must be increasing"),
    ({"dt": 0.0}, OperatingPointError, r"dt must be finite and > 0 s, got 0\.0"),
    ({"mu": -1.0}, VehicleParameterError, r"mu must be finite and > 0 \[-\], got -1\.0"),
    ({"mu": 5.0}, VehicleParameterError, r"mu must be >= 0\.01 and <= 3 \[-\]"),
    ({"tire": "linear"}, VehicleParameterError, "linear tire has no a_y limit: give mu"),
    ({"tire": "pacejka", "mu": 0.9}, VehicleParameterError, "Magic Formula shapes"),
    ({"tire": "fiala"}, VehicleParameterError, "needs mu"),
    ({"tire": 3, "mu": 0.9}, OptionError, "tire must be None .* a Tire or one of 'linear'"),
    ({"tire": "brush", "mu": 0.9}, OptionError, "got 'brush'"),
    ({"kind": "sine", "mu": 0.9}, OptionError, "kind must be one of 'steer', 'speed'"),
    ({"outputs": ["x_0"], "mu": 0.9}, OptionError, "outputs must be one of"),
    ({"outputs": [], "mu": 0.9}, OptionError, "at least one"),
])
def test_bad_input_is_refused(kwargs, error, pattern):
    car = Vehicle.from_preset("chapter")
    with pytest.raises(error, match=pattern) as info:
        laziness_limit(car, **kwargs)
    assert isinstance(info.value, ValueError)


def test_result_to_json_and_lookup(fiala_steer):
    data = json.loads(json.dumps(fiala_steer.to_dict()))
    assert data["tire"] == "fiala" and data["kind"] == "steer" and data["mu"] == MU
    assert len(data["errors"]["linear"]["r"]) == len(LIMIT_LEVELS)
    never = [c for c in data["crossings"] if c["status"] == "never"]
    assert never and all(c["level"] is None and c["a_y"] is None for c in never)
    assert data["units"]["a_y"] == "m/s^2"
    with pytest.raises(OptionError, match="threshold"):
        fiala_steer.crossing("linear", 0.2)
    with pytest.raises(OptionError, match="prediction"):
        fiala_steer.crossing("chapter", 0.05)


# -- the figure ------------------------------------------------------------------------------

def _overlaps(boxes):
    return [(a, b) for i, (a, ba) in enumerate(boxes) for b, bb in boxes[i + 1:]
            if ba.overlaps(bb)]


def test_plot_marks_the_crossings_without_overlapping_text(fiala_steer):
    res = plot_laziness_limit(fiala_steer)
    fig, ax = res.figure, res.ax
    crossed = [c for c in fiala_steer.crossings if c.status == "crossed" and c.output != "worst"]
    assert len(res.artists["crossings"]) == len(crossed)
    for dot, c in zip(res.artists["crossings"], crossed, strict=True):
        assert dot.get_xdata()[0] == c.level and dot.get_ydata()[0] == 100 * c.threshold
    assert [h.get_ydata()[0] for h in res.artists["thresholds"]] == [5.0, 10.0]
    assert "[fraction of the $a_y$ limit]" in ax.get_xlabel() and "[%]" in ax.get_ylabel()
    assert "[m/s$^2$]" in res.artists["top_axis"].get_xlabel()
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    texts = [ax.title, ax.xaxis.label, ax.yaxis.label, res.artists["top_axis"].xaxis.label,
             *ax.get_legend().get_texts()]
    for axis in (ax.xaxis, ax.yaxis, res.artists["top_axis"].xaxis):
        texts += [t.label1 if axis is not res.artists["top_axis"].xaxis else t.label2
                  for t in axis.get_major_ticks()]
    boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in texts
             if t.get_visible() and t.get_text()]
    assert _overlaps(boxes) == []
    # the legend sits outside the axes: it covers no curve
    assert not ax.get_legend().get_window_extent(renderer).overlaps(
        ax.get_window_extent(renderer))
    plt.close(fig)
    with pytest.raises(OptionError, match="outputs must be among"):
        plot_laziness_limit(fiala_steer, outputs=["kappa"])


def test_result_reprs_are_short_and_name_the_limits(fiala_steer):
    text = repr(fiala_steer)
    assert len(text) <= 300
    assert f"a_y_limit={fiala_steer.a_y_limit:.4g}" in text
    worst = fiala_steer.crossing("linear", 0.05)
    assert f"linear_a_y=({worst.a_y:.4g}, " in text
    one = repr(worst)
    assert len(one) <= 300 and f"status='{worst.status}'" in one
