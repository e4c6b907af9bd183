"""
Clothoid roads
==============

The Euler spiral of eqs. (1.80)-(1.81) (Fig. 1.23), and the chapter's two
sample roads built from it with exact values: a line-free road 1 (arcs of
160 m and 80 m joined by a clothoid) and road 2 (clothoid, circle of 100 m,
mirror clothoid, straight exit). The feasibility report checks each road at
the chapter's speed against the 0.5 g limit of the linear model.
"""

import matplotlib.pyplot as plt

from lazyveh_ctrl import Vehicle, roads
from lazyveh_ctrl.feasibility import check_feasibility
from lazyveh_ctrl.plotting.roads import plot_clothoid

car = Vehicle.from_preset("chapter")
plot_clothoid(a=200.0, t_range=(-5.0, 5.0))

fig, axes = plt.subplots(1, 2, figsize=(10, 4.5))
for ax, (road, v_x) in zip(axes, [(roads.chapter_road_1(), 20.0),
                                  (roads.chapter_road_2(), 22.0)], strict=True):
    smp = road.sample(1.0)
    ax.plot(smp.x, smp.y, "k-", label=road.name)
    xo, yo = road.center_of_curvature(smp.s)
    ax.plot(xo, yo, "C2--", label="centre of curvature (1.99)")
    ax.set_aspect("equal")
    ax.legend(fontsize="small")
    rep = check_feasibility(car, road, v_x)
    print(f"{road.name} at {v_x:g} m/s: feasible={rep.feasible}, "
          f"max a_y={rep.max_a_y:.3f} m/s^2, "
          f"highest speed={rep.v_x_max:.2f} m/s")
    for w in rep.warnings:
        print("   warning:", w)

plt.show()
