"""
Speed profiles: slow into the bend, speed up out of it
======================================================

The chapter drives its roads at one constant speed. A driver brakes before a
bend and accelerates out of it. ``speed_profile.limit`` builds the fastest
speed along the road that keeps ``|a_y| = v_x^2 |kappa(s)|`` within 4 m/s^2
and ``a_x`` within [-3, 2] m/s^2 (the classic forward-backward pass), and
``follow_road`` drives it: the reference point moves at ``ds/dt = v_x(s)``, the
plant is the LPV bicycle at ``v_x(t)``, the feed-forward laws and the LQR gains
are scheduled on the instantaneous speed.

The static law ``kappa / S_kappa(v_x)`` now misses the road by tens of
centimetres: every change of curvature, and every change of speed on a bend,
changes the steady side slip ``S_beta delta`` at once while the yaw rate lags
by ``tau S_r delta``, and the course drifts by about
``Delta delta (S_beta - tau S_r)``. The exact inverse of the LPV
path-curvature dynamics keeps the car within centimetres, and LQR feedback
holds it there on a car whose tires differ by 20 %.
"""

import matplotlib.pyplot as plt

from lazyveh_ctrl import Vehicle, follow_road, roads, speed_profile
from lazyveh_ctrl.plotting import plot_speed_profile

car = Vehicle.from_preset("chapter")
road = roads.chapter_road_1()
limits = {"a_y_max": 4.0, "a_x_min": -3.0, "a_x_max": 2.0, "v_x_max": 30.0}
prof = speed_profile.limit(car, road, **limits)
worse = car.replace(cornering_stiffness_front=1.2 * car.cornering_stiffness_front,
                    cornering_stiffness_rear=0.8 * car.cornering_stiffness_rear)

runs = [follow_road(car, road, prof, law="static", a_y_max=4.0),
        follow_road(car, road, prof, law="inverse", a_y_max=4.0),
        follow_road(car, road, prof, law="inverse", feedback="lqr", plant=worse,
                    a_y_max=4.0)]
plot_speed_profile(prof, road, a_y_max=limits["a_y_max"], results=runs)

print(f"road 1 in {runs[0].duration:.2f} s at {prof.v_x.min():.2f} to "
      f"{prof.v_x.max():.2f} m/s")
for res in runs:
    name = res.law + (f" + {res.feedback} (C1 x 1.2, C2 x 0.8)" if res.feedback else "")
    print(f"{name:34s} max cross-track error {res.max_cross_track_error:.4f} m, "
          f"max |a_y| {res.max_a_y:.3f} m/s^2")
plt.show()
