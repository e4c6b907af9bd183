"""
Steady-state surface maps
=========================

The steady-state responses of the chapter's car over a grid of forward
speeds and steer angles (Figs. 1.13-1.15), with transient steer ramps at
20 m/s drawn over the yaw-rate surface: the faster the ramp, the further the
transient lifts off the steady-state surface (Sect. 1.3.1).
"""

import control as ct
import numpy as np

from lazyveh_ctrl import Vehicle, lateral_plant, steady_state_map
from lazyveh_ctrl.plotting import plot_surface_map

car = Vehicle.from_preset("chapter")
result = steady_state_map(car, np.linspace(5.0, 30.0, 26), np.radians(np.linspace(0, 3, 16)))

# %%
# Steer ramps 0 -> 2.7 deg at 20 m/s in 1 s and 2 s (the red curves of Fig. 1.14).
v_x, delta_1 = 20.0, np.radians(2.7)
plant = lateral_plant(car, v_x)
trajectories = []
for duration, color in ((1.0, "red"), (2.0, "darkred")):
    t = np.linspace(0.0, duration + 1.0, 301)
    delta = delta_1 * np.clip(t / duration, 0.0, 1.0)
    response = ct.forced_response(plant, t, delta)
    trajectories.append({"v_x": np.full_like(t, v_x), "delta": delta,
                         "value": response.outputs[plant.output_labels.index("r")],
                         "label": f"ramp in {duration:g} s", "color": color})

plot_surface_map(result, "r", trajectories=trajectories)

# %%
# The lateral-acceleration surface (Fig. 1.15); 0.5 g is reached at 2.7 deg
# at 20 m/s, eq. (1.74).
plot_surface_map(result, "a_y")
