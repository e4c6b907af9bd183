"""
Handling diagram: where the linear tire ends
============================================

The chapter's tires are linear, so its car understeers by the same amount at
every lateral acceleration. With a saturating tire (here the Fiala brush
model, friction 0.9) the steer needed, delta - l kappa, grows faster and
faster until an axle saturates at the limit a_y = mu g. The understeer
gradient starts at the linear value K l of eq. (1.31) and leaves it well
before the limit: that is where steady-state predictions built on the linear
S-gains stop being exact.
"""

import dataclasses

import matplotlib.pyplot as plt
import numpy as np

from lazyveh_ctrl import Tire, Vehicle, handling_diagram
from lazyveh_ctrl.plotting import plot_handling_diagram

car = Vehicle.from_preset("chapter")
fiala = dataclasses.replace(car, tire=Tire("fiala", mu=0.9))
diagram = handling_diagram(fiala, v_x=20.0)
plot_handling_diagram(diagram)

linear_gradient = car.stability_factor * car.wheelbase
off = np.abs(diagram.understeer_gradient / linear_gradient - 1) > 0.1
print(f"limit a_y = {diagram.a_y_limit:.3f} m/s^2 (mu g = {0.9 * 9.81:.3f}), "
      f"{diagram.limit_behaviour}; the gradient is 10 % off K l from "
      f"a_y = {diagram.a_y[np.argmax(off)]:.2f} m/s^2")
plt.show()
