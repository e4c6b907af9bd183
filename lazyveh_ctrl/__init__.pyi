"""Type stub of :mod:`lazyveh_ctrl`: the names its ``__getattr__`` loads on first use.

Keep it equal to ``_EXPORTS`` and ``_SUBMODULES`` in ``__init__.py``
(tests/test_namespace.py checks it).
"""

from . import actuator as actuator
from . import cli as cli
from . import core as core
from . import errors as errors
from . import failure as failure
from . import feasibility as feasibility
from . import follow as follow
from . import identify as identify
from . import laziness as laziness
from . import maneuvers as maneuvers
from . import maps as maps
from . import margins as margins
from . import mpc as mpc
from . import nonlinear as nonlinear
from . import opendrive as opendrive
from . import plant as plant
from . import plotting as plotting
from . import proving_ground as proving_ground
from . import report as report
from . import roads as roads
from . import robustness as robustness
from . import simulation as simulation
from . import speed_profile as speed_profile
from . import steering as steering
from . import symbolic as symbolic
from . import tires as tires
from . import vehicle as vehicle
from .actuator import Actuator as Actuator
from .failure import FailureLevel as FailureLevel
from .failure import failure_level as failure_level
from .feasibility import (
    Limits as Limits,
)
from .follow import FollowOptions as FollowOptions
from .follow import FollowResult as FollowResult
from .follow import follow_road as follow_road
from .laziness import compare_qss as compare_qss
from .laziness import laziness_limit as laziness_limit
from .laziness import laziness_map as laziness_map
from .laziness import qss_response as qss_response
from .maneuvers import (
    Maneuver as Maneuver,
)
from .maps import icr_map as icr_map
from .maps import inverse_icr as inverse_icr
from .maps import steady_state_map as steady_state_map
from .nonlinear import handling_diagram as handling_diagram
from .nonlinear import nonlinear_path_model as nonlinear_path_model
from .nonlinear import nonlinear_steady_state as nonlinear_steady_state
from .nonlinear import simulate_nonlinear as simulate_nonlinear
from .plant import Handling as Handling
from .plant import LateralPlantFamily as LateralPlantFamily
from .plant import handling as handling
from .plant import lag_times as lag_times
from .plant import lateral_plant as lateral_plant
from .plant import lateral_plant_lpv as lateral_plant_lpv
from .plant import path_model as path_model
from .plant import steady_state_derivative as steady_state_derivative
from .plant import steady_state_gains as steady_state_gains
from .robustness import (
    sweep as sweep,
)
from .simulation import (
    simulate as simulate,
)
from .tires import (
    Tire as Tire,
)
from .vehicle import (
    Vehicle as Vehicle,
)

__version__: str
__all__ = [
    "Actuator",
    "FailureLevel",
    "FollowOptions",
    "FollowResult",
    "Handling",
    "LateralPlantFamily",
    "Limits",
    "Maneuver",
    "Tire",
    "Vehicle",
    "compare_qss",
    "failure_level",
    "follow_road",
    "handling",
    "handling_diagram",
    "icr_map",
    "inverse_icr",
    "lag_times",
    "lateral_plant",
    "lateral_plant_lpv",
    "laziness_limit",
    "laziness_map",
    "nonlinear_path_model",
    "nonlinear_steady_state",
    "path_model",
    "qss_response",
    "simulate",
    "simulate_nonlinear",
    "steady_state_derivative",
    "steady_state_gains",
    "steady_state_map",
    "sweep",
    "actuator",
    "cli",
    "core",
    "errors",
    "failure",
    "feasibility",
    "follow",
    "identify",
    "laziness",
    "maneuvers",
    "maps",
    "margins",
    "mpc",
    "nonlinear",
    "opendrive",
    "plant",
    "plotting",
    "proving_ground",
    "report",
    "roads",
    "robustness",
    "simulation",
    "speed_profile",
    "steering",
    "symbolic",
    "tires",
    "vehicle",
]
