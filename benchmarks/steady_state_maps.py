"""Steady-state maps on 10^6 (v_x, delta) points: closed form vs ct.dcgain loop.

Run: python benchmarks/steady_state_maps.py
Prints both times, measured in the same run, their ratio, and the largest
difference between the two results.
"""

import time

import control as ct
import numpy as np

from lazyveh_ctrl import Vehicle, lateral_plant, steady_state_gains


def closed_form(car, v, d):
    gains = steady_state_gains(car, v)            # (n_v, 5)
    return gains[:, None, :] * d[None, :, None]   # (n_v, n_d, 5)


def dcgain_loop(car, v, d):
    out = np.empty((v.size, d.size, 5))
    for i, speed in enumerate(v):
        out[i] = np.ravel(ct.dcgain(lateral_plant(car, speed)))[None, :] * d[:, None]
    return out


def best_of(fn, *args, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best, result


def main():
    car = Vehicle.from_preset("chapter")
    v = np.linspace(1.0, 40.0, 1000)
    d = np.deg2rad(np.linspace(-3.0, 3.0, 1000))
    steady_state_gains(car, 10.0)  # build the lambdified kernel outside the timing
    t_closed, a = best_of(closed_form, car, v, d)
    t_loop, b = best_of(dcgain_loop, car, v, d, repeat=1)
    print(f"points: {v.size * d.size:,} (v_x x delta), 5 outputs each")
    print(f"closed form (lambdified sympy):   {t_closed * 1e3:9.2f} ms")
    print(f"loop of ct.dcgain per speed:      {t_loop * 1e3:9.2f} ms")
    print(f"ratio (dcgain loop / closed form): {t_loop / t_closed:9.1f}x")
    print(f"max relative difference: {np.max(np.abs(a - b)) / np.max(np.abs(b)):.2e}")


if __name__ == "__main__":
    main()
