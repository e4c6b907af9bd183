"""Results behave in a REPL: short reprs that name the key numbers (core/reprs.py)."""

import numpy as np
import pytest

from lazyveh_ctrl import (
    LateralPlantFamily,
    Tire,
    Vehicle,
    handling,
    handling_diagram,
    icr_map,
    inverse_icr,
    maneuvers,
    nonlinear_steady_state,
    roads,
    speed_profile,
    steady_state_map,
    steering,
)
from lazyveh_ctrl.core.reprs import MAX_REPR, brief, short_repr
from lazyveh_ctrl.maps import tangent_point_curve
from lazyveh_ctrl.robustness import sweep

CAR = Vehicle.from_preset("chapter")
FIALA = CAR.replace(tire=Tire("fiala", mu=0.9))
ROAD = roads.chapter_road_2()


def _sweep():
    def study(cars):
        return {"K": [handling(c).stability_factor for c in cars]}
    return sweep(study, CAR, spread={"mass": 0.1}, n=4, seed=1)


# builder, one key attribute whose value the repr must show (4 significant digits)
RESULTS = {
    "Handling": (lambda: handling(CAR), "stability_factor"),
    "LateralPlantFamily": (lambda: LateralPlantFamily(CAR, np.linspace(5, 40, 36)), None),
    "SteadyStateMap": (lambda: steady_state_map(CAR, np.linspace(5, 30, 26),
                                                np.linspace(0.001, 0.03, 30)), None),
    "ICRMap": (lambda: icr_map(CAR, np.linspace(5, 30, 26), np.linspace(0.001, 0.03, 30)),
               None),
    "TangentPointCurve": (lambda: tangent_point_curve(CAR, np.linspace(5, 30, 26)),
                          "tangent_speed"),
    "ICRInverse": (lambda: inverse_icr(CAR, -1.0, 120.0), "v_x"),
    "HandlingDiagram": (lambda: handling_diagram(FIALA, 20.0, n=21), "a_y_limit"),
    "NonlinearSteadyState": (lambda: nonlinear_steady_state(FIALA, 20.0,
                                                            np.linspace(0.001, 0.05, 50)),
                             "a_x"),
    "FeedForward": (lambda: steering.feedforward(CAR, ROAD, 20.0, np.linspace(0, 30, 3001)),
                    "v_x"),
    "LQRDesign": (lambda: steering.lqr_schedule(CAR), None),
    "SpeedProfile": (lambda: speed_profile.limit(CAR, ROAD, a_y_max=3.0, a_x_min=-3.0,
                                                 a_x_max=2.0, v_x_max=30.0), None),
    "Maneuver": (lambda: maneuvers.chapter_speed_ramp(CAR), "duration"),
    "SweepResult": (_sweep, "seed"),
    "RoadSamples": (lambda: ROAD.evaluate(np.linspace(0.0, 900.0, 901)), None),
    "Continuity": (lambda: ROAD.continuity(), None),
    "Projection": (lambda: ROAD.project(np.linspace(0, 90, 10), np.linspace(0, 9, 10)), None),
    "ReproductionResult": (lambda: _reproduction(), "wall_time"),
    "FollowResult": (lambda: _follow(), "v_x"),
    "FollowMetrics": (lambda: _follow().metrics, None),
    "RunSetup": (lambda: _setup(), "v_x"),
    "FailureLevel": (lambda: _failure(), "on_road_up_to"),
    "FeasibilityReport": (lambda: _feasibility(), "max_delta"),
    "ClosedLoopSetup": (lambda: _setup_lqr().kernel, "substeps"),
    "Pieces": (lambda: ROAD.pieces, None),
    "Road": (lambda: roads.Road([roads.Line(1.0)] * 40, name="long"), "length"),
    "Finding": (lambda: _feasibility().findings[0], "limit"),
}


def _feasibility():
    from lazyveh_ctrl.feasibility import check_feasibility

    return check_feasibility(CAR, ROAD, 20.0, delta_max=0.01)


def _follow():
    from lazyveh_ctrl import follow_road

    if "follow" not in _CACHE:
        plants = [CAR, CAR.replace(mass=1100.0), CAR.replace(mass=1200.0),
                  CAR.replace(mass=900.0), CAR.replace(mass=950.0)]
        _CACHE["follow"] = follow_road(CAR, ROAD, 20.0, plant=plants, dt=0.05,
                                       feedback="lqr")
    return _CACHE["follow"]


_CACHE = {}


def _setup():
    from lazyveh_ctrl.follow import prepare_follow

    return prepare_follow(CAR, ROAD, 20.0)


def _setup_lqr():
    from lazyveh_ctrl import FollowOptions
    from lazyveh_ctrl.follow import prepare_follow

    return prepare_follow(CAR, ROAD, 20.0, FollowOptions(feedback="lqr"))


def _failure():
    from lazyveh_ctrl.failure import FailureLevel

    levels = np.linspace(10.0, 30.0, 41)
    return FailureLevel("static", None, "speed", levels, 0.1 * levels, 2.0, 24.5, 24.0, 25.0)


def _reproduction():
    from pathlib import Path

    from lazyveh_ctrl.report import ReproductionResult, TableRow

    rows = [TableRow("k", "quantity", "1.0", 1.0, "m", "reproduced")] * 40
    return ReproductionResult(out=Path("lazyveh-report"), vehicle=CAR, quick=True, figures=[],
                              rows=rows, numbers={"a": 1.0}, wall_time=12.5)


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_result_repr_is_short_and_names_its_key_numbers(name):
    build, key = RESULTS[name]
    result = build()
    assert type(result).__name__ == name
    text = repr(result)
    assert len(text) <= MAX_REPR, text
    assert text.startswith(f"{name}(") and text.endswith(")")
    assert "array([" not in text and "\n" not in text  # no numpy dump
    if key is not None:
        assert f"{key}={getattr(result, key):.4g}" in text, text


def test_brief_rules():
    assert brief(None) == "None" and brief(True) == "True" and brief(np.int64(3)) == "3"
    assert brief(1234.5678) == "1235"
    # an array: its shape and the range of its finite values
    assert brief(np.array([[np.nan, 1.0], [2.0, np.inf]])) == "array(2x2, 1..2)"
    assert brief(np.array([0.5, 0.25])) == "[0.5, 0.25]"
    assert brief(("mass",)) == "('mass',)" and brief([1, 2]) == "[1, 2]"
    assert brief(tuple(range(9))) == "<9 tuple>"
    # a dict of numbers in full, a nested one by its keys
    assert brief({"e_y": 0.02}) == "{'e_y': 0.02}"
    assert brief({"K": {"mean": 1.0}}) == "{'K'}"
    assert brief(CAR) == "Vehicle('chapter')"
    assert brief("x" * 100) == repr("x" * 37 + "...")


def test_short_repr_is_capped():
    class Big:
        pass

    big = Big()
    text = short_repr(big, **{f"k{i}": float(i) for i in range(200)})
    assert len(text) == MAX_REPR and text.endswith("...)")


def test_sweep_result_is_a_sequence_of_its_records():
    res = _sweep()
    assert len(res) == 4 and list(res) == res.records and res[0] is res.records[0]
    assert [rec["mass"] for rec in res] == res.column("mass").tolist()
    assert res[-1] == res.records[3] and res[1:3] == res.records[1:3]
