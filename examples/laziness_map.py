"""
Laziness map: how fast may the inputs change?
=============================================

Figs. 1.19-1.22 of the chapter claim that a smaller rate of change keeps the
vehicle closer to its steady state ("lazier") and that a smaller change keeps
the deviation shorter. The laziness map turns these claims into numbers: the
maximum QSS deviation of a_y and the time it exceeds 1 % of a_y,max, over a
grid of ramp magnitude x ramp rate, for steer and speed ramps. All ramps of a
map run as one batch through the fast engine.
"""

import matplotlib.pyplot as plt

from lazyveh_ctrl import Vehicle
from lazyveh_ctrl.laziness import laziness_map
from lazyveh_ctrl.plotting import plot_laziness_map

car = Vehicle.from_preset("chapter")
for kind in ("steer", "speed"):
    lmap = laziness_map(car, kind)
    plot_laziness_map(lmap)
    print(kind, lmap.claims)
plt.show()
