"""core/model.py (hand-written) against core/derived.py (generated from sympy): two paths."""

import numpy as np
import pytest

from lazyveh_ctrl.core import derived
from lazyveh_ctrl.core.model import (
    force_coefficients,
    lateral_acceleration,
    speed_coefficients,
    state_matrices,
)

N = 200


@pytest.fixture
def sample(rng):
    """Seeded random vehicles (wide ranges, under- and oversteer), speeds and states."""
    params = np.column_stack([rng.uniform(300, 30000, N), rng.uniform(0.3, 4.0, N),
                              rng.uniform(0.3, 4.0, N), rng.uniform(100, 2e5, N),
                              rng.uniform(1e4, 5e5, N), rng.uniform(1e4, 5e5, N)])
    v_x = rng.uniform(0.5, 80.0, N)
    v_y, r, delta = rng.normal(0.0, [[1.0], [0.5], [0.05]], (3, N))
    return params, v_x, v_y, r, delta


def test_lateral_acceleration_is_the_generated_force_over_mass(sample):
    # eq. (1.4): m a_y = F_y of the force system, eqs. (1.7)-(1.8)
    params, v_x, v_y, r, delta = sample
    got = lateral_acceleration(params, v_x, v_y, r, delta)
    force = derived.force_system(*params.T, v_x, v_y, r, delta)[..., 0]
    want = force / params[:, 0]
    # each term alone, so that a wrong sign or factor in any one of them shows
    terms = [np.abs(derived.force_system(*params.T, v_x, *u)[..., 0]) / params[:, 0]
             for u in ((v_y, 0 * r, 0 * delta), (0 * v_y, r, 0 * delta),
                       (0 * v_y, 0 * r, delta))]
    scale = np.max(terms, axis=0)
    assert np.all(np.abs(got - want) <= 1e-12 * scale)
    # and the output row a_y of the generated state space, eq. (1.70)
    _, _, c, d = derived.state_space(*params.T, v_x)
    row = c[:, 3, 0] * v_y + c[:, 3, 1] * r + d[:, 3, 0] * delta
    assert np.all(np.abs(got - row) <= 1e-12 * scale)


def test_lateral_acceleration_broadcasts_over_speeds(sample):
    params, v_x, v_y, r, delta = sample
    grid = lateral_acceleration(params[:3, None, :], v_x[None, :5], v_y[0], r[0], delta[0])
    assert grid.shape == (3, 5)
    np.testing.assert_allclose(
        grid[2, 4], lateral_acceleration(params[2], v_x[4], v_y[0], r[0], delta[0]),
        rtol=1e-15)


def test_state_matrices_are_the_generated_ones(sample):
    params, v_x, *_ = sample
    a, b = state_matrices(params, v_x)
    a_d, b_d, _, _ = derived.state_space(*params.T, v_x)
    np.testing.assert_allclose(a, a_d, rtol=1e-12, atol=0)
    np.testing.assert_allclose(b, b_d[..., 0], rtol=1e-12, atol=0)


def test_force_and_speed_coefficients_are_the_generated_ones(sample):
    params, v_x, *_ = sample
    got = force_coefficients(params, v_x)
    want = derived.force_coefficients(*params.T, v_x)
    for i, name in enumerate(("C_r", "C_beta", "C_delta", "D_r", "D_beta", "D_delta")):
        scale = np.abs(want[..., 1]) if name.startswith("C") else np.abs(want[..., 3] * v_x)
        assert np.all(np.abs(got[name] - want[..., i]) <= 1e-12 * scale), name
    # P = v_x (A + v_x e1 e2^T) and B, eq. (1.14), at every speed
    p00, p01, p10, p11, b0, b1 = speed_coefficients(params)
    a_d, b_d, _, _ = derived.state_space(*params.T, v_x)
    a_d = a_d.copy()
    a_d[:, 0, 1] += v_x
    np.testing.assert_allclose(np.stack([p00, p01, p10, p11], axis=-1).reshape(-1, 2, 2),
                               a_d * v_x[:, None, None], rtol=1e-11,
                               atol=1e-12 * np.abs(a_d * v_x[:, None, None]).max())
    np.testing.assert_allclose(np.stack([b0, b1], axis=-1), b_d[..., 0], rtol=1e-12)
