"""Matplotlib figures of lazyveh-ctrl (the outside layer).

Every function takes ``ax=None`` (a new figure is made when it is None),
returns the figure and its artists, and never calls ``show()``. Nothing in
the core or the systems layer imports this package.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "plot_pole_locus": "handling",
    "plot_bode_family": "handling",
    "plot_steady_state_responses": "handling",
    "plot_handling_diagram": "handling",
    "plot_laziness_limit": "handling",
    "plot_surface_map": "maps",
    "plot_icr_map": "maps",
    "plot_tangent_point": "maps",
    "plot_maneuver_inputs": "transient",
    "plot_qss_comparison": "transient",
    "plot_laziness_map": "transient",
    "plot_clothoid": "roads",
    "plot_road_following": "roads",
    "plot_sideslip_detail": "roads",
    "plot_speed_effect": "roads",
    "plot_cross_track_error": "roads",
    "plot_speed_profile": "roads",
    "plot_margins": "margins",
    "plot_proving_ground": "proving_ground",
    "plot_fit": "identify",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return __all__
