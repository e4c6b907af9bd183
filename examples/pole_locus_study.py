"""
Pole locus and critical speed of an oversteer car
=================================================

The chapter's car with a1 and a2 swapped is oversteer (K < 0). As the speed
grows one pole of the lateral plant moves right along the real axis and
crosses the origin at the critical speed v_c = sqrt(-1/K) (eq. 1.30). The
closed form is cross-checked by root finding on the locus.
"""

import matplotlib.pyplot as plt

from lazyveh_ctrl import Vehicle, handling
from lazyveh_ctrl.plant import critical_speed_on_locus
from lazyveh_ctrl.plotting import plot_pole_locus, plot_steady_state_responses

car = Vehicle.from_preset("oversteer-demo")
h = handling(car)
print(f"K = {h.stability_factor:.6g} s^2/m^2 ({h.steer_behaviour})")
print(f"critical speed sqrt(-1/K):        {h.critical_speed:.9f} m/s")
print(f"where the pole locus crosses zero: {critical_speed_on_locus(car):.9f} m/s")

result = plot_pole_locus(car)
plot_steady_state_responses(car)
plt.show()
