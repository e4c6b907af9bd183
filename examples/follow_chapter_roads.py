"""
Following the chapter's roads with feed-forward
===============================================

The chapter steers with the steady-state law delta = kappa(s)/S_kappa(v_x)
(Sect. 1.3.4, Figs. 1.24-1.25). Here it is compared with the same law read
ahead by the lag of the path curvature ("preview") and with the exact
dynamic inverse of delta -> a_y/v_x^2 ("inverse"). Road 1 at 20 m/s needs
a_y = 5.0 m/s^2, just above 0.5 g, so it is run with ``check=False`` and
the report says so. Fig. 1.26 (side slip) and Fig. 1.27 (effect of v_x) are
drawn from the same runs.
"""

import matplotlib.pyplot as plt

from lazyveh_ctrl import Vehicle, roads
from lazyveh_ctrl.follow import follow_road
from lazyveh_ctrl.plotting.roads import (
    plot_cross_track_error,
    plot_road_following,
    plot_sideslip_detail,
    plot_speed_effect,
)

car = Vehicle.from_preset("chapter")
cases = [(roads.chapter_road_1(), 20.0), (roads.chapter_road_2(), 22.0)]

for road, v_x in cases:
    runs = [follow_road(car, road, v_x, law=law, check=False)
            for law in ("static", "preview", "inverse")]
    for r in runs:
        print(f"{road.name} {v_x:g} m/s {r.law:8s} max |e| = {r.max_cross_track_error:.4f} m, "
              f"rms = {r.rms_cross_track_error:.4f} m")
    plot_road_following(runs[0])
    plot_cross_track_error(runs).ax.set_title(f"{road.name} at {v_x:g} m/s")

road1 = roads.chapter_road_1()
plot_sideslip_detail(follow_road(car, road1, 20.0, check=False))
plot_speed_effect([follow_road(car, road1, v, check=False) for v in (10.0, 15.0, 20.0)])
plt.show()
