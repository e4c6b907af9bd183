"""lazyveh-ctrl: vehicle lateral dynamics on python-control.

The toolbox of the chapter "Vehicles Are Lazy: On Predicting Vehicle
Transient Dynamics by Steady-State Responses" (Milani, Marzbani, Khazaei,
Jazar): the sympy-derived linear bicycle model as an LPV family of
:class:`control.StateSpace` systems, steady-state responses and handling,
transient vs quasi-steady-state simulation, ICR maps, clothoid roads and
path following.

Names and submodules are loaded on first use (a module ``__getattr__``), so
``import lazyveh_ctrl`` is fast and imports neither python-control nor sympy;
``__init__.pyi`` states the same names for type checkers and IDEs.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    "Vehicle": "vehicle",
    "lateral_plant": "plant",
    "lateral_plant_lpv": "plant",
    "LateralPlantFamily": "plant",
    "steady_state_gains": "plant",
    "steady_state_derivative": "plant",
    "lag_times": "plant",
    "handling": "plant",
    "Handling": "plant",
    "path_model": "plant",
    "Maneuver": "maneuvers",
    "simulate": "simulation",
    "qss_response": "laziness",
    "compare_qss": "laziness",
    "laziness_map": "laziness",
    "laziness_limit": "laziness",
    "steady_state_map": "maps",
    "icr_map": "maps",
    "inverse_icr": "maps",
    "follow_road": "follow",
    "FollowOptions": "follow",
    "FollowResult": "follow",
    "failure_level": "failure",
    "FailureLevel": "failure",
    "Limits": "feasibility",
    "Tire": "tires",
    "Actuator": "actuator",
    "handling_diagram": "nonlinear",
    "nonlinear_steady_state": "nonlinear",
    "nonlinear_path_model": "nonlinear",
    "simulate_nonlinear": "nonlinear",
    "sweep": "robustness",
}
#: Every submodule, loaded on first attribute access as the names above
#: (``lazyveh_ctrl.plant`` works after ``import lazyveh_ctrl``);
#: tests/test_namespace.py checks that the list is the package's modules.
_SUBMODULES = ("actuator", "cli", "core", "errors", "failure", "feasibility", "follow",
               "identify", "laziness", "maneuvers", "maps", "margins", "mpc", "nonlinear",
               "opendrive", "plant", "plotting", "proving_ground", "report", "roads", "robustness",
               "simulation", "speed_profile", "steering", "symbolic", "tires", "vehicle")

__all__ = sorted(_EXPORTS) + list(_SUBMODULES)


def __getattr__(name: str):
    if name in _EXPORTS:
        module = importlib.import_module(f".{_EXPORTS[name]}", __name__)
        value = getattr(module, name)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        module = importlib.import_module(f".{name}", __name__)
        globals()[name] = module
        return module
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return __all__
