"""
Maneuver 2: a steer ramp at constant speed
==========================================

The chapter's second maneuver: at 20 m/s the steer rises at 1 deg/s from 0
to the angle that gives a_y = 4.91 m/s^2 in steady state (eq. 1.74), then is
held for 5 s. Under a ramp of rate rho the transient settles at the QSS value
plus rho G'(0): it lags by tau = -G'(0)/G(0), which the symbolic model gives
in closed form.
"""

import math

import matplotlib.pyplot as plt
import numpy as np

from lazyveh_ctrl import Vehicle, compare_qss, lag_times, maneuvers, steady_state_derivative
from lazyveh_ctrl.plotting import plot_maneuver_inputs, plot_qss_comparison

car = Vehicle.from_preset("chapter")
m2 = maneuvers.chapter_steer_ramp(car)
cmp = compare_qss(car, m2)

plot_maneuver_inputs(m2)
for signal in ("v_y", "r", "a_y"):
    plot_qss_comparison(cmp, signal)

t_1 = m2.time[1]
i = int(np.argmin(np.abs(cmp.transient.time - t_1)))
predicted = math.radians(1.0) * steady_state_derivative(car, 20.0)
tau = lag_times(car, 20.0)
for k, name in enumerate(("v_y", "r", "beta", "a_y", "kappa")):
    print(f"{name:6s} offset at t_1: simulated {cmp[name].error[i]: .6e}, "
          f"rho G'(0) {predicted[k]: .6e}; lag tau = {tau[k]:.4f} s "
          f"(least squares {cmp[name].lag_ls:.4f} s)")
plt.show()
