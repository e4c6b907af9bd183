"""
ICR map and tangent point
=========================

The loci of steady-state instantaneous centres of rotation in the body frame
(eqs. 1.78-1.79, Fig. 1.17): black lines at constant speed, green lines at
constant steer. Over it, the transient ICR of a steer ramp 1 -> 2 deg at
20 m/s in 1 s and in 0.5 s (Fig. 1.22). Then the tangent point against speed
(Fig. 1.18), and the inverse map: the (v_x, delta) that put the ICR at a
wanted point.
"""

import control as ct
import numpy as np

from lazyveh_ctrl import Vehicle, icr_map, inverse_icr, lateral_plant
from lazyveh_ctrl.core.kinematics import body_icr
from lazyveh_ctrl.plotting import plot_icr_map, plot_tangent_point

car = Vehicle.from_preset("chapter")
result = icr_map(car, np.arange(5.0, 31.0, 5.0), np.radians(np.linspace(0.2, 3.0, 8)))

# %%
# Transient ICR paths, starting from the steady state at 1 deg.
v_x, delta_0, delta_1 = 20.0, np.radians(1.0), np.radians(2.0)
plant = lateral_plant(car, v_x)
x_ss = -np.linalg.solve(plant.A, plant.B)[:, 0] * delta_0
paths = []
for duration, color in ((1.0, "red"), (0.5, "blue")):
    t = np.linspace(0.0, 2.0, 401)
    delta = delta_0 + (delta_1 - delta_0) * np.clip(t / duration, 0.0, 1.0)
    out = ct.forced_response(plant, t, delta, X0=x_ss).outputs
    beta, kappa = (out[plant.output_labels.index(name)] for name in ("beta", "kappa"))
    x_0, y_0 = body_icr(beta, kappa)
    paths.append({"x_0": x_0, "y_0": y_0, "label": f"1 -> 2 deg in {duration:g} s",
                  "color": color})

plot_icr_map(result, paths=paths)

# %%
# The tangent point moves from the rear axle forward through the mass centre
# at the tangent speed, 15 m/s for this car.
plot_tangent_point(car, np.linspace(0.5, 30.0, 60))

# %%
# Inverse ICR: the inputs that put the ICR 150 m to the left, 1 m ahead.
sol = inverse_icr(car, 1.0, 150.0)
print(f"v_x = {sol.v_x:.2f} m/s, delta = {np.degrees(sol.delta):.3f} deg, "
      f"a_y = {sol.a_y:.2f} m/s^2")
