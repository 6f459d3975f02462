"""Scale invariance: the package works in L = B = 1; a dimensional arch of half
length L and bending modulus B must give the same curve in P L^2/B against dy/L.

The reference is the dimensional problem solved directly by its own shooting,
with L and B kept in the equations (no rescaling anywhere): so the test checks the
package's nondimensional formulation against the physics, not against itself."""
import math

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from elastica_bvp import linear, run

TOL = 1e-8


def dimensional_pinned_push(phi, L, B, delta, f_guess):
    """Force P on a pinned-pinned arch of half length L, modulus B, pushed down by delta.

    Shot from the centre (s = 0: theta = x = z = 0, unknown curvature) to the end
    (s = L: moment-free, at the end's fixed position), the opposite direction to the
    package's shooting, and solved by scipy's fsolve from the end forces f_guess
    (dimensional). A pushed arch has other symmetric equilibria at the same delta
    (past its limit points): the guess picks the one on the loading path, and the
    check is that the package's point, rescaled, solves the dimensional equations."""
    R = L / phi
    H = R * (1 - math.cos(phi))

    def f(s, y, fx, fy):
        th, ka = y[0], y[1]
        return [ka, (fx * math.sin(th) + fy * math.cos(th)) / B, math.cos(th), -math.sin(th)]

    def mismatch(q):
        k0, fx, fy = q
        y = solve_ivp(f, (0.0, L), [0.0, k0, 0.0, 0.0], args=(fx, fy), method="DOP853",
                      rtol=1e-13, atol=1e-13 * max(L, 1 / R)).y[:, -1]
        return [(y[1] - 1 / R) * L, (y[2] - R * math.sin(phi)) / L, (y[3] + H - delta) / L]

    q, info, ok, msg = fsolve(mismatch, [1 / R, *f_guess], xtol=1e-13, full_output=True)
    assert ok == 1 and max(map(abs, mismatch(q))) < 1e-11, msg
    return 2 * q[2]


@settings(max_examples=6, deadline=None)
@example(phi_deg=40.0, L=1.0, B=1.0, frac=0.25)   # past the limit point: several equilibria
@given(phi_deg=st.floats(40, 130), L=st.floats(0.2, 5.0), B=st.floats(0.05, 20.0),
       frac=st.floats(0.02, 0.3))
def test_L_and_B_scale_out(phi_deg, L, B, frac):
    phi = math.radians(phi_deg)
    dy = frac * (1 - math.cos(phi)) / phi          # dy/L, a fraction of the height
    res = run({"arch": {"phi_deg": phi_deg}, "ends": {"support": "pinned"},
               "load": {"path": [0.0, dy]},
               "solver": {"tol": TOL, "follow": "symmetric"}})
    assert res.status == 0, res.message
    P = res.points["P"][-1]
    # a guess 5 % off the package's forces, in dimensional units
    guess = [1.05 * res.points["fx"][-1] * B / L ** 2, 0.95 * res.points["fy"][-1] * B / L ** 2]
    P_dim = dimensional_pinned_push(phi, L, B, dy * L, guess)
    # the package's tol 1e-8 (the reference is 1e-11), on a force of order K_pin dy
    assert P_dim * L ** 2 / B == pytest.approx(P, rel=1e-6, abs=1e-6 * linear.K_pin(phi) * dy)


def test_the_linear_guess_finds_the_loading_path_where_it_is_unique():
    """Without the package's guess: a deep enough arch at a small push has one
    symmetric equilibrium near the linear one, and it is the package's."""
    phi_deg, L, B = 110.0, 2.5, 0.7
    phi = math.radians(phi_deg)
    dy = 0.02
    res = run({"arch": {"phi_deg": phi_deg}, "ends": {"support": "pinned"},
               "load": {"path": [0.0, dy]}, "solver": {"tol": TOL}})
    fy = 0.5 * float(linear.K_pin(phi)) * dy * B / L ** 2
    P_dim = dimensional_pinned_push(phi, L, B, dy * L,
                                    [fy * float(linear.fx_over_fy_pinned(phi)), fy])
    assert P_dim * L ** 2 / B == pytest.approx(res.points["P"][-1], rel=1e-6)
