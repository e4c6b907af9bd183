"""
Laziness limit: where steady-state predictions stop working
===========================================================

The chapter's steer ramp (maneuver 2: 0 -> delta_1 at 20 m/s in its time
t_1, then held) is scaled to lateral accelerations from 0.1 to 0.95 of the
chapter car's limit on a Fiala tire (friction 0.9, limit mu g = 8.83 m/s^2)
and run on the nonlinear plant. Each run is predicted by quasi-steady states
in two ways: the chapter's linear S-gains times the steer, and the nonlinear
steady state at each instant's steer. The figure shows each prediction's max
error relative to the signal's peak against the a_y level, with the 5 % and
10 % thresholds; the markers are the laziness limits, where the errors pass
them.

The linear S-gains pass 10 % on the yaw rate r below half the limit; the
nonlinear steady state still predicts r within 5 % to about 0.9 of it. The
lateral velocity v_y misses by more than 10 % at every level with either
prediction: its lag (Sect. 1.3.1) is larger than the tire's effect.
"""

import matplotlib.pyplot as plt

from lazyveh_ctrl import Vehicle
from lazyveh_ctrl.laziness import laziness_limit
from lazyveh_ctrl.plotting import plot_laziness_limit

car = Vehicle.from_preset("chapter")
limit = laziness_limit(car, tire="fiala", mu=0.9, kind="steer")
plot_laziness_limit(limit)

for prediction in ("linear", "nonlinear"):
    for threshold in limit.thresholds:
        c = limit.crossing(prediction, threshold, "r")
        where = (f"at {c.level:.2f} of the limit ({c.a_y:.2f} m/s^2)"
                 if c.status == "crossed" else c.status.replace("_", " "))
        print(f"r, {prediction} prediction, {threshold:.0%}: {where}")
plt.show()
