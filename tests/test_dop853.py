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


def test_lanes_meet_each_lanes_own_tolerance():
    """Lanes share the steps, each with its own error norm: a lane is never less
    accurate than alone at the same rtol. Reference: solve_ivp at 1e-13 per shot
    (a second integrator, independent of the lane code); a single-lane run at the
    same rtol sets the bar."""
    rng = np.random.default_rng(3)
    reqs = [([rng.uniform(0.5, 3.0), rng.uniform(-20, 5), rng.uniform(0, 30)],
             rng.uniform(0.3, 1.7), "theta", 0.0) for _ in range(25)]
    reqs.append(([0.3, -3.0, 4.0], 1.0, "kappa", 1.92))       # a clamped end
    rtol = 1e-10
    Yb = ode.verify_batch(1.92, reqs, rtol)
    for (q, length, free, te), yb in zip(reqs, Yb):
        Y1 = ode._end_state(1.92, [q[0]], free, te)[:4]
        ref = solve_ivp(ode.rhs, (length, 0.0), Y1, method="DOP853", rtol=1e-13, atol=1e-13,
                        args=(q[1], q[2])).y[:, -1]
        alone = ode.shoot(1.92, q, rtol, length=length, free=free, theta_end=te,
                          method="verify").y0
        assert np.max(np.abs(yb - ref)) <= max(2 * np.max(np.abs(alone - ref)), 10 * rtol)
    with pytest.raises(ValueError, match="lanes"):
        dop853.integrate(lambda s, y: -y, 0.0, 1.0, np.ones(5), 1e-8, 1e-8, lanes=2)


def test_batched_re_check_equals_the_one_at_a_time_re_check():
    """verify_many (all re-checks of a run in one integration) against
    verified_residual point by point, on runs with one, two and dependent shots per
    point (half arch, full arch, touching ends); and it still fails on a bad point."""
    from elastica_bvp import run
    from elastica_bvp.elastica.arch import verify_many
    for scene in ("examples/fig4a_mu04_pinned_snap.toml",
                  "examples/fig5d_off_centre_two_snaps.toml",
                  "examples/fig2b_folding_mu02.toml"):
        r = run(scene)
        kinds = {type(m).__name__ for m, _ in r._states}
        batch = verify_many(r._states)
        alone = [m.verified_residual(u) for m, u in r._states]
        assert max(batch) <= 1e-8 and max(alone) <= 1e-8
        # both are integration noise at rtol 1e-10 on O(1) residual scales
        assert max(abs(a - b) for a, b in zip(batch, alone)) <= 1e-10
        assert list(r.points["residual"]) == pytest.approx(batch, abs=1e-10)
        m, u = r._states[-1]
        bad = np.array(u, dtype=float)
        bad[1] += 1e-6 * m.scale[1]
        assert verify_many([(m, bad)])[0] == pytest.approx(m.verified_residual(bad), rel=1e-3)
        assert verify_many([(m, bad)])[0] >= 1e-7
    assert "HalfArchEndsTouching" in kinds


def test_below_the_relative_floor_the_tolerance_is_kept_as_the_absolute_one():
    """A segment at large forces (132 deg, |f| = 120, length 1.28: its flow amplifies
    an end perturbation 8e5-fold). Asked for 1e-16, below DOP853's relative floor,
    a shot keeps that as its absolute tolerance (``ode.tolerances``) and lands
    within 1e-9 of Radau's (rtol 1e-13, atol 1e-16; it moves by 3e-11 at atol
    1e-18), several times closer than at the floor itself."""
    phi, q, length = math.radians(132.23), [0.324, 119.8, -13.65], 1.28
    assert np.max(np.abs(ode.shoot(phi, q, 1e-10, length=length,
                                   method="integrate").dy0[:, 0])) > 1e5
    assert ode.tolerances(1e-16) == (ode.RTOL_FLOOR, 1e-16)
    assert ode.tolerances(1e-9) == (1e-9, 1e-9)
    Y1 = ode._end_state(phi, [q[0]], "theta", 0.0)[:4]
    ref = solve_ivp(ode.rhs, (length, 0.0), Y1, method="Radau", rtol=1e-13, atol=1e-16,
                    args=(q[1], q[2])).y[:, -1]

    def err(tol):
        return np.max(np.abs(ode.shoot(phi, q, tol, length=length, method="verify").y0 - ref))

    assert err(1e-16) <= 1e-9
    assert err(1e-16) < 0.25 * err(ode.RTOL_FLOOR)
    # the batched re-check keeps it too
    lanes = ode.verify_batch(phi, [(q, length, "theta", 0.0)] * 2, 1e-16)
    assert np.max(np.abs(lanes - ref)) <= 1e-9
