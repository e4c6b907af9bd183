"""core.embedded: the DOP853 pair on Python floats, its step control and its interpolant."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from lazyveh_ctrl.core import embedded


def oscillator(t, a, b):
    return b, -a


def test_dop853_is_the_closed_form_of_an_oscillator_between_and_at_the_steps():
    """y'' = -y from (1, 0): cos t, -sin t at 1001 times through the 7th-order interpolant,
    and the interpolant is the step's start at theta = 0."""
    steps, y1, _ = embedded.dop853(oscillator, 0.0, 10.0, (1.0, 0.0), rtol=1e-10,
                                   atol=(1e-12, 1e-12))
    t = np.linspace(0.0, 10.0, 1001)
    y = embedded.dense_values(steps, t)
    np.testing.assert_allclose(y, [np.cos(t), -np.sin(t)], rtol=0, atol=2e-10)
    assert y1 == pytest.approx((math.cos(10.0), -math.sin(10.0)), abs=1e-10)
    np.testing.assert_array_equal(embedded.dense_values(steps, steps.t), steps.y.T)
    assert 20 < steps.t.size < 80 and steps.t[-1] + steps.h[-1] == 10.0


@pytest.mark.parametrize("rtol", [1e-6, 1e-9])
def test_dop853_takes_scipys_steps(rtol):
    """The step control is Hairer's, as solve_ivp's DOP853 runs it: the same number of
    accepted steps, at the same times to rounding, on van der Pol's oscillator, whose
    relaxation rejects steps; the interpolant within the tolerance's reach of a 1e-13
    solution."""
    def vdp(t, a, b):
        return b, 5.0 * (1.0 - a * a) * b - a

    steps, y1, _ = embedded.dop853(vdp, 0.0, 10.0, (2.0, 0.0), rtol=rtol,
                                   atol=(rtol * 1e-2,) * 2)
    ref = solve_ivp(lambda t, y: vdp(t, *y), (0.0, 10.0), [2.0, 0.0], method="DOP853",
                    rtol=rtol, atol=rtol * 1e-2)
    # the same steps; their ends drift apart by rounding (other sums of the same stages)
    assert steps.t.size == ref.t.size - 1
    np.testing.assert_allclose(steps.t, ref.t[:-1], rtol=1e-5)
    fine = solve_ivp(lambda t, y: vdp(t, *y), (0.0, 10.0), [2.0, 0.0], method="DOP853",
                     rtol=1e-12, atol=1e-14, dense_output=True)
    t = np.linspace(0.0, 10.0, 201)
    assert np.max(np.abs(embedded.dense_values(steps, t) - fine.sol(t))) < 1e4 * rtol
    assert np.max(np.abs(np.array(y1) - fine.sol(10.0))) < 1e4 * rtol


def test_dop853_check_and_step_limits():
    def grow(t, a):
        return (a * a,)

    def check(t, y):
        if not abs(y[0]) <= 1e3:
            raise OverflowError(t)

    with pytest.raises(OverflowError):  # y = 1/(1 - t) passes 1e3 before t = 1
        embedded.dop853(grow, 0.0, 2.0, (1.0,), rtol=1e-8, atol=(1e-10,), check=check)
    with pytest.raises(RuntimeError, match="more than 5 steps"):
        embedded.dop853(oscillator, 0.0, 100.0, (1.0, 0.0), rtol=1e-12, atol=(1e-14,) * 2,
                        max_steps=5)
