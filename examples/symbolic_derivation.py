"""
Symbolic derivation of the bicycle model
========================================

sympy derives the linear bicycle model from the tire law up: the force-system
coefficients (eqs. 1.7-1.8), the state space (1.14), the transfer functions
from the steer angle to each output, and the steady-state responses as their
DC gains (1.21-1.24, 1.40). This script prints them in LaTeX, checks them
against the chapter's nominal closed forms (1.62)-(1.66), and draws the pole
locus over speed from the derived characteristic polynomial.
"""

import matplotlib.pyplot as plt
import numpy as np
import sympy as sp

from lazyveh_ctrl import symbolic
from lazyveh_ctrl.core.conventions import OUTPUTS, STEADY_STATE_NAMES

model = symbolic.derive()
sym = symbolic.symbols()
v = sym["v_x"]

print("A(v_x) =", symbolic.latex("A"))
for name in OUTPUTS:
    print(f"G_{name}(s) =", symbolic.latex(f"G_{name}"))
for name in STEADY_STATE_NAMES:
    print(f"{name} =", symbolic.latex(name))
print("K =", symbolic.latex("K"))

# %%
# The chapter's vehicle and its printed closed forms (1.62)-(1.66).
nominal = {sym["mass"]: 1000, sym["a1"]: 1, sym["a2"]: sp.Rational(3, 2),
           sym["yaw_inertia"]: 1650, sym["cornering_stiffness_front"]: 60000,
           sym["cornering_stiffness_rear"]: 60000}
printed = {
    "S_y": -2 * v * (v**2 - 225) / (v**2 + 750),
    "S_r": 300 * v / (v**2 + 750),
    "S_beta": -(2 * v**2 - 450) / (v**2 + 750),
    "S_a": 300 * v**2 / (v**2 + 750),
    "S_kappa": 300 / (v**2 + 750),
}
for name, expr in printed.items():
    derived = model.steady_state[name].subs(nominal)
    same = sp.simplify(derived - expr) == 0
    print(f"{name}: derived {sp.factor(derived)}  chapter {expr}  identical: {same}")
    assert same

# %%
# The pole locus over speed, from the derived characteristic polynomial
# det(sI - A(v_x)) of the chapter's vehicle: two real poles at low speed that
# meet and become a complex pair as v_x grows.
s = sym["s"]
poly = sp.Poly(model.characteristic_polynomial.subs(nominal), s)
coefficients = sp.lambdify(v, poly.all_coeffs(), modules="numpy")
speeds = np.linspace(3.0, 40.0, 75)
poles = np.array([np.roots(np.array(coefficients(x), dtype=float)) for x in speeds])
fig, ax = plt.subplots(figsize=(6, 4))
for k in range(poles.shape[1]):
    points = ax.scatter(poles[:, k].real, poles[:, k].imag, c=speeds, s=12, cmap="viridis")
fig.colorbar(points, ax=ax, label="$v_x$ [m/s]")
ax.set_xlabel("real part [1/s]")
ax.set_ylabel("imaginary part [rad/s]")
ax.set_title("Poles of the derived model, chapter vehicle")
ax.grid(True, alpha=0.3)
plt.show()
