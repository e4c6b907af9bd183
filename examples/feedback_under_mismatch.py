"""
Feedback under model mismatch
=============================

The chapter closes by noting that feedback must correct what feed-forward
cannot. The plant here has its rear cornering stiffness 20 % low and its
front 20 % high, which makes it neutral-steer: every feed-forward law
designed on the nominal model leaves road 2. An LQR on the path errors
(e_y, e_y_dot, e_psi, e_psi_dot), scheduled over v_x with python-control's
``create_statefbk_iosystem``, brings the error back to millimetres. The loop
is broken at the steer input to read the margins with
``ct.stability_margins``.
"""

import control as ct
import matplotlib.pyplot as plt
import numpy as np

from lazyveh_ctrl import Vehicle, roads, steering
from lazyveh_ctrl.follow import follow_road
from lazyveh_ctrl.plotting.roads import plot_cross_track_error

car = Vehicle.from_preset("chapter")
worse = car.replace(cornering_stiffness_rear=0.8 * car.cornering_stiffness_rear,
                    cornering_stiffness_front=1.2 * car.cornering_stiffness_front)
road = roads.chapter_road_2()
v_x = 22.0

design = steering.lqr_schedule(car)
print("LQR gain at 22 m/s [rad/m, rad s/m, rad/rad, rad s/rad]:", np.round(design.gain(v_x), 4))
for plant, name in ((car, "nominal"), (worse, "mismatched")):
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(
        steering.loop_transfer(car, v_x, plant=plant, design=design))
    print(f"{name:10s} plant: phase margin {pm:.1f} deg at {wgc:.2f} rad/s")

runs = [follow_road(car, road, v_x, law=law, plant=worse) for law in ("static", "inverse")]
runs += [follow_road(car, road, v_x, law="inverse", feedback="lqr", plant=worse,
                     design=design)]
for r in runs:
    print(f"{r.law:8s} {str(r.feedback):5s} max |e| = {r.max_cross_track_error:.4g} m, "
          f"max steer rate = {r.max_delta_rate:.4f} rad/s")

fig, axes = plt.subplots(2, 1, figsize=(7, 6))
plot_cross_track_error(runs[:2], ax=axes[0]).ax.set_title("open loop: the car leaves the road")
plot_cross_track_error(runs[2:], ax=axes[1]).ax.set_title("inverse + LQR")

ct.bode_plot(steering.loop_transfer(car, v_x, plant=worse, design=design))
plt.show()
