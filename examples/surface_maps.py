"""
Steady-state surface maps
=========================

The steady-state responses of the chapter's car over a grid of forward
speeds and steer angles (Figs. 1.13-1.15), with the transient trajectories of
Fig. 1.16 drawn over them: speed ramps 10 -> 25 m/s at the steer of eq.
(1.71) in 2 s and 4 s (blue), and steer ramps 0 -> delta_1 at 20 m/s in 1 s
and 2 s (red). The faster the ramp, the further the transient lifts off the
steady-state surface (Sect. 1.3.1).
"""

import warnings

import matplotlib.pyplot as plt
import numpy as np

from lazyveh_ctrl import Vehicle, maneuvers, simulate, steady_state_map
from lazyveh_ctrl.errors import LinearTireWarning
from lazyveh_ctrl.plotting import plot_surface_map

car = Vehicle.from_preset("chapter")
result = steady_state_map(car, np.linspace(5.0, 30.0, 26), np.radians(np.linspace(0, 3, 16)))

# %%
# The scenario pairs of Fig. 1.16, simulated by the fast engine. ``scenario_pairs``
# builds every pair of the chapter, and the chapter's own Fig. 1.19 (10 -> 30 m/s
# at 2 deg) and Fig. 1.21 (1 -> 3 deg at 20 m/s) pairs go beyond the linear-tire
# limit of 0.5 g on purpose, with a LinearTireWarning each; the Fig. 1.16 pairs
# drawn here stay inside it, so those two warnings are silenced.
with warnings.catch_warnings():
    warnings.simplefilter("ignore", LinearTireWarning)
    pairs = maneuvers.scenario_pairs(car)
runs = [(m, color) for m, color in zip(pairs["fig_1_16_speed"], ("tab:blue", "navy"),
                                       strict=True)]
runs += [(m, color) for m, color in zip(pairs["fig_1_16_steer"], ("tab:red", "darkred"),
                                        strict=True)]

for signal in ("v_y", "r", "a_y"):
    trajectories = []
    for m, color in runs:
        resp = simulate(car, m)
        trajectories.append({"v_x": resp.inputs[0], "delta": resp.inputs[1],
                             "value": resp.outputs[signal], "label": m.description,
                             "color": color})
    plot_surface_map(result, signal, trajectories=trajectories)

plt.show()
