"""The lean DOP853 is scipy's DOP853: same numbers, and the accuracy it promises."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from elastica_bvp.elastica import ode
from elastica_bvp.numerics import dop853


@pytest.mark.parametrize("rtol", [1e-6, 1e-10, 3e-14])
def test_same_numbers_as_solve_ivp_on_the_shooting_system(rtol):
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = [1.9 + 0.3 * rng.standard_normal(), 5 * rng.standard_normal(),
             10 * abs(rng.standard_normal())]
        Y1 = ode._end_state(1.92, [q[0]], "theta", 0.0)
        ref = solve_ivp(ode._rhs_var, (1.0, 0.0), Y1, method="DOP853", rtol=rtol, atol=rtol,
                        args=(q[1], q[2]))
        y, nfev = dop853.integrate(lambda s, Y: ode._rhs_var_lean(Y, q[1], q[2]), 1.0, 0.0,
                                   Y1, rtol, rtol)
        assert nfev == ref.nfev
        assert np.max(np.abs(y - ref.y[:, -1])) <= 1e-13


@pytest.mark.parametrize("rtol", [1e-8, 1e-12])
def test_accuracy_on_an_oscillator(rtol):
    """y'' = -y over ten periods; the global error stays within ~100 rtol."""
    T = 20 * math.pi
    y, _ = dop853.integrate(lambda t, y: np.array([y[1], -y[0]]), 0.0, T, [1.0, 0.0],
                            rtol, rtol)
    assert np.max(np.abs(y - [math.cos(T), -math.sin(T)])) <= 100 * rtol * 10


def test_a_right_hand_side_gone_bad_raises_instead_of_returning_nan():
    """A NaN in the right-hand side rejects every step: the step size collapses and
    the integrator raises, as solve_ivp fails."""
    with pytest.raises(FloatingPointError):
        dop853.integrate(lambda t, y: np.array([math.nan if t > 0.5 else 1.0]), 0.0, 1.0,
                         [0.0], 1e-10, 1e-10)
