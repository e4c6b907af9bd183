"""
Maneuver 1: a speed ramp at constant steer
==========================================

The chapter's first maneuver: v_x rises from 10 to 25 m/s at 7.5 m/s^2, is
held, and falls back, at the constant steer that gives a_y = 4.91 m/s^2 in
steady state at 25 m/s (eq. 1.71). The transient response follows the
quasi-steady-state (QSS) one closely: the vehicle is lazy.
"""

import matplotlib.pyplot as plt

from lazyveh_ctrl import Vehicle, compare_qss, maneuvers, simulate
from lazyveh_ctrl.plotting import plot_maneuver_inputs, plot_qss_comparison

car = Vehicle.from_preset("chapter")
m1 = maneuvers.chapter_speed_ramp(car)
resp = simulate(car, m1)                 # control.TimeResponseData, named signals
cmp = compare_qss(car, m1, resp)

plot_maneuver_inputs(m1)
for signal in ("v_y", "r", "a_y"):
    plot_qss_comparison(cmp, signal)

for name, rec in cmp.summary.items():
    print(f"{name:6s} max |transient - QSS| = {rec['max_abs_error']:.4g} {rec['unit']}"
          f" at t = {rec['t_of_max']:.2f} s")
plt.show()
