"""
Above the critical speed
========================

An oversteer car is unstable above its critical speed v_c (eq. 1.30): one
pole of the lateral plant is in the right half plane. The static and preview
laws steer the steady state, which no longer exists; the exact inverse of the
transfer function from steer to path curvature needs none: its poles are the
zeros of that transfer function, in the left half plane at every speed.

At 1.2 v_c on road 2, inverse + LQR holds the oversteer demo car within
0.5 m of the road (top). Without feedback the exact inverse of an exact
model would, in theory, hold it; a plant 2 % off the model (C2 x 0.98)
diverges, its error from the model's nominal motion growing as
exp(lambda t) with lambda the plant's unstable pole (bottom), until the run
passes the divergence bound: ``DivergenceError``, a result (the CLI prints
"diverged at t = ... s" and exits 3).
"""

import matplotlib.pyplot as plt
import numpy as np

from lazyveh_ctrl import Maneuver, Vehicle, roads, simulate, steering
from lazyveh_ctrl.core.model import state_matrices
from lazyveh_ctrl.errors import DivergenceError
from lazyveh_ctrl.follow import FollowOptions, follow_road, prepare_follow
from lazyveh_ctrl.plant import critical_speeds
from lazyveh_ctrl.plotting.roads import plot_cross_track_error

car = Vehicle.from_preset("oversteer-demo")
worn = car.replace(cornering_stiffness_rear=0.98 * car.cornering_stiffness_rear, name="C2 x 0.98")
road = roads.chapter_road_2()
v_x = 1.2 * float(critical_speeds(car.params))
lam = float(np.max(np.linalg.eigvals(state_matrices(worn.params, v_x)[0]).real))
print(f"v_c = {v_x / 1.2:.4g} m/s, v_x = {v_x:.4g} m/s; plant poles "
      f"{np.linalg.eigvals(state_matrices(car.params, v_x)[0]).round(3)} 1/s; inverse poles "
      f"(the zeros of a_y/(v_x^2 delta)) {steering.inverse_system(car, v_x).poles().round(3)}")

held = [follow_road(car, road, v_x, plant=plant, law="inverse", feedback="lqr", check=False)
        for plant in (car, worn)]
for r in held:
    print(f"inverse + LQR, plant {r.plant.name}: max |e| = {r.max_cross_track_error:.3f} m")

# without feedback: the run diverges; its part before that, against the model's nominal
options = FollowOptions(law="inverse", check=False)
try:
    follow_road(car, road, v_x, plant=worn, options=options)
except DivergenceError as exc:
    print(f"inverse alone on the worn plant: diverged at t = {exc.time:.4g} s ({exc.signal} "
          f"passed {exc.bound:g} {exc.unit})")
    t_end = exc.time
setup = prepare_follow(car, road, v_x, options, plant=worn)
t = setup.timepts[setup.timepts < t_end - 1.0]
ff = setup.feedforward
x0 = setup.initial_states(worn.params[None])[0]
run = simulate(worn, Maneuver(t, np.full(t.size, v_x), ff.delta[:t.size], x0=x0), timepts=t)
error = np.abs(run.outputs["v_y"] - ff.v_y[:t.size])

fig, axes = plt.subplots(2, 1, figsize=(7, 6))
labels = [f"plant {r.plant.name}: max {r.max_cross_track_error:.3f} m" for r in held]
plot_cross_track_error(held, ax=axes[0], labels=labels).ax.set_title(
    f"inverse + LQR at 1.2 v_c = {v_x:.3g} m/s: on the road")
axes[1].semilogy(t, error, label="|v_y - v_y of the model| (plant C2 x 0.98, no feedback)")
axes[1].semilogy(t, error[-1] * np.exp(lam * (t - t[-1])), "--",
                 label=f"exp(lambda t), lambda = {lam:.3f} 1/s (the plant's unstable pole)")
axes[1].set_xlabel("t [s]")
axes[1].set_ylabel("model error [m/s]")
axes[1].set_title(f"inverse alone: diverged at t = {t_end:.3g} s")
axes[1].legend(fontsize="small")
fig.subplots_adjust(hspace=0.45)
plt.show()
