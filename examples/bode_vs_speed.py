"""
Bode family over speed
======================

The lateral plant is a linear parameter-varying family over v_x. Its
frequency responses from the steer angle to yaw rate and to lateral
acceleration show how the car's bandwidth and damping change with speed.
"""

import control as ct
import matplotlib.pyplot as plt
import numpy as np

from lazyveh_ctrl import LateralPlantFamily, Vehicle
from lazyveh_ctrl.plotting import plot_bode_family

car = Vehicle.from_preset("chapter")
plot_bode_family(car, v_x=(10, 15, 20, 25, 30), output="r")
plot_bode_family(car, v_x=(10, 15, 20, 25, 30), output="a_y")

fam = LateralPlantFamily(car, np.linspace(5, 40, 8))
for v, sys in zip(fam.v_x, fam, strict=True):
    wn, zeta, _ = ct.damp(sys, doprint=False)
    print(f"v_x = {v:5.1f} m/s  wn = {wn[0]:6.3f} rad/s  zeta = {zeta[0]:.3f}")
plt.show()
