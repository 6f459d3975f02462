"""The closed-form (Jacobi elliptic) shot against independent sources: the
exact circle at F = 0, DOP853 on the elastica and its variational equations,
and whole runs shot by the integrator alone."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from elastica_bvp import run
from elastica_bvp.elastica import ode, pendulum

REF_RTOL = 1e-13
# DOP853's global error at rtol 1e-13 over a unit length is ~1e-12 (and its
# floor, 100 eps); the closed form is ~1e-13 (rounding in the elliptic functions).
VALUE_TOL = 2e-11


def _reference(theta0, kappa0, fx, fy, t):
    sol = solve_ivp(ode.rhs, (0.0, t), [theta0, kappa0, 0.0, 0.0], method="DOP853",
                    rtol=REF_RTOL, atol=REF_RTOL, args=(fx, fy))
    return sol.y[:, -1]


def _state(rng, regime):
    """A random state and force in the given regime (w^2 < F librates)."""
    while True:
        F = 10 ** rng.uniform(-8, 2.5)
        ang = rng.uniform(-math.pi, math.pi)
        fx, fy = F * math.cos(ang), F * math.sin(ang)
        th, ka = rng.uniform(-4, 4), rng.uniform(-4, 4)
        h0 = 0.5 * (th + ang - math.pi)
        w2 = 0.25 * ka * ka + F * math.sin(h0) ** 2
        if (w2 < F) == (regime == "librate") and abs(w2 / F - 1) > 1e-3 and w2 > 1e-4:
            return th, ka, fx, fy


@pytest.mark.parametrize("regime", ["librate", "rotate"])
def test_values_match_dop853(regime):
    rng = np.random.default_rng(11 if regime == "librate" else 12)
    for _ in range(60):
        th, ka, fx, fy = _state(rng, regime)
        t = -rng.uniform(0.05, 1.0)
        T, K, X, Z, ok = pendulum.flow(th, ka, fx, fy, t)
        assert ok
        ref = _reference(th, ka, fx, fy, t)
        err = np.abs(np.array([T, K, X, Z]) - ref) / (1 + np.abs(ref))
        assert err.max() <= VALUE_TOL, (th, ka, fx, fy, t, err)


def test_lanes_on_both_sides_of_the_separatrix():
    """One call whose lanes librate and rotate (as a difference stencil near
    the separatrix does) gives each lane its own regime's answer."""
    F, theta = 4.0, math.pi + 0.6
    base = 4.0 * (F - F * math.sin(0.3) ** 2)
    kappa = np.sqrt(base * (1 + np.array([-1e-2, -1e-3, 1e-3, 1e-2])))
    T, K, X, Z, ok = pendulum.flow(theta, kappa, F, 0.0, -1.0)
    assert ok.all()
    for i, ka in enumerate(kappa):
        ref = _reference(theta, ka, F, 0.0, -1.0)
        assert np.max(np.abs(np.array([T[i], K[i], X[i], Z[i]]) - ref)) <= VALUE_TOL


@pytest.mark.parametrize("kappa0", [1.92, -0.7, 3.0])
def test_unloaded_rod_is_the_exact_circle(kappa0):
    """F = 0 (and F = 1e-12): the arc of curvature kappa0, in closed form."""
    th0, t = 0.4, np.linspace(-1.0, 1.0, 9)
    for F in (0.0, 1e-12):
        T, K, X, Z, ok = pendulum.flow(th0, kappa0, F, 0.0, t)
        assert ok.all()
        assert np.allclose(T, th0 + kappa0 * t, atol=1e-12)
        assert np.allclose(K, kappa0, atol=1e-12)
        assert np.allclose(X, (np.sin(th0 + kappa0 * t) - math.sin(th0)) / kappa0, atol=1e-12)
        assert np.allclose(Z, (np.cos(th0 + kappa0 * t) - math.cos(th0)) / kappa0, atol=1e-12)


def test_jacobian_matches_the_variational_equations():
    """Where the closed form vouches for its derivatives, they agree with
    DOP853's variational equations to JAC_TOL; it refuses only rarely."""
    rng = np.random.default_rng(3)
    refused = 0
    for _ in range(120):
        phi, q0 = rng.uniform(0.3, 3.0), rng.uniform(-1.0, 3.5)
        F, ang = 10 ** rng.uniform(-6, 2.3), rng.uniform(-math.pi, math.pi)
        fx, fy = F * math.cos(ang), F * math.sin(ang)
        free = "theta" if rng.random() < 0.5 else "kappa"
        Y1 = ode._end_state(phi, [q0], free, phi)
        got = pendulum.shot(Y1[:2], 0 if free == "theta" else 1, fx, fy, 1.0)
        if got is None:
            refused += 1
            continue
        ref = solve_ivp(ode._rhs_var, (1.0, 0.0), Y1, method="DOP853", rtol=REF_RTOL,
                        atol=REF_RTOL, args=(fx, fy)).y[:, -1]
        D = ref[4:].reshape(4, 3)
        assert np.max(np.abs(got[0] - ref[:4]) / (1 + np.abs(ref[:4]))) <= VALUE_TOL
        assert np.max(np.abs(got[1] - D)) <= 10 * pendulum.JAC_TOL * (1 + np.abs(D).max())
    assert refused <= 12


@pytest.mark.parametrize("theta,fx,fy", [(0.9391928908971807, 22.49159431923117, -8.347192381178171),
                                          (0.6010913590655579, 60.544753370580494, -14.305219051985476),
                                          (0.5104674828534651, 85.21129582990245, -17.124218981274215)])
def test_large_force_derivatives_with_smaller_steps(theta, fx, fy, monkeypatch):
    """Shots of a 166 deg arch's long segment (length 1.105, |f| = 24 .. 87, from a
    deep push): at the default step the two difference quotients disagree (the map
    varies on a scale finer than FD_STEP: its derivatives reach 300 .. 7e4), and the
    shot was refused. With smaller steps it is returned, and its value and
    derivatives agree with DOP853's variational equations, the value to VALUE_TOL
    and the derivatives to 10 JAC_TOL of the largest."""
    phi, length = 2.899529520235609, 1.105233862183031
    Y1 = ode._end_state(phi, [theta], "theta", phi)
    with monkeypatch.context() as m:
        m.setattr(pendulum, "FD_TRIES", 1)
        assert pendulum.shot(Y1[:2], 0, fx, fy, length) is None
    got = pendulum.shot(Y1[:2], 0, fx, fy, length)
    assert got is not None
    ref = solve_ivp(ode._rhs_var, (length, 0.0), Y1, method="DOP853", rtol=REF_RTOL,
                    atol=REF_RTOL, args=(fx, fy)).y[:, -1]
    D = ref[4:].reshape(4, 3)
    assert np.abs(D).max() > 250     # large derivatives: the map amplifies its inputs
    assert np.max(np.abs(got[0] - ref[:4]) / (1 + np.abs(ref[:4]))) <= VALUE_TOL
    assert np.max(np.abs(got[1] - D)) <= 10 * pendulum.JAC_TOL * (1 + np.abs(D).max())


def _near_separatrix(rng, regime, d):
    """A state whose w^2 is F (1 -+ d) (librating / rotating), a random force, and a
    segment short enough (sqrt(F) length <= 3) that DOP853 at REF_RTOL is a
    reference to VALUE_TOL: the flow amplifies its inputs at most e^3-fold."""
    F, ang = 10 ** rng.uniform(0.0, 2.0), rng.uniform(-math.pi, math.pi)
    # a librating state may lie at the saddle's own curvature (kappa = 0: a rod
    # along the force); a rotating one needs kappa^2 / 4 > F d
    ka = 0.0 if regime == "librate" and rng.random() < 0.5 else \
        rng.choice([-1, 1]) * 2 * math.sqrt(F) * rng.uniform(0.1, 0.9)
    sh2 = 1.0 + (d if regime == "rotate" else -d) - ka * ka / (4 * F)
    h0 = rng.choice([-1, 1]) * math.asin(math.sqrt(sh2))
    length = min(1.0, 3.0 / math.sqrt(F)) * rng.uniform(0.3, 1.0)
    return 2 * h0 - ang + math.pi, ka, F * math.cos(ang), F * math.sin(ang), length


@pytest.mark.parametrize("regime", ["librate", "rotate"])
def test_states_near_the_separatrix_are_shot_in_closed_form(regime):
    """Within 1e-6 of the separatrix (w^2 = F, relative) scipy's functions, which
    take m, lose the digits of 1 - m (1e-7 in sn at 1 - m = 1e-8), and the closed
    form refused: a rod lying by the saddle (theta along a compressive force,
    kappa ~ 0: a pressed hinge's neighbour at large loads) was integrated on every
    shot. From m1 = 1 - m taken without cancellation (Landen's sequence from
    k' = sqrt(m1), int cos(phi) from Jacobi's epsilon) values agree with DOP853
    to VALUE_TOL, down to 1e-15 from the separatrix, and the shot's derivatives
    with the variational equations to 10 JAC_TOL of the largest."""
    rng = np.random.default_rng(21 if regime == "librate" else 22)
    for d in [1e-7, 1e-9, 1e-11, 1e-13, 1e-15] * 2:
        th, ka, fx, fy, length = _near_separatrix(rng, regime, d)
        T, K, X, Z, ok = pendulum.flow(th, ka, fx, fy, -length)
        assert ok
        ref = _reference(th, ka, fx, fy, -length)
        assert np.max(np.abs(np.array([T, K, X, Z]) - ref) / (1 + np.abs(ref))) <= VALUE_TOL
        for free in ("theta", "kappa"):
            Y1 = ode._end_state(ka, [th if free == "theta" else ka], free, th)
            got = pendulum.shot(Y1[:2], 0 if free == "theta" else 1, fx, fy, length)
            assert got is not None, (d, free)
            var = solve_ivp(ode._rhs_var, (length, 0.0), Y1, method="DOP853", rtol=REF_RTOL,
                            atol=REF_RTOL, args=(fx, fy)).y[:, -1]
            D = var[4:].reshape(4, 3)
            assert np.max(np.abs(got[0] - var[:4]) / (1 + np.abs(var[:4]))) <= VALUE_TOL
            assert np.max(np.abs(got[1] - D)) <= 10 * pendulum.JAC_TOL * (1 + np.abs(D).max())


def test_the_landen_sequence_gives_jacobis_functions_near_m_1():
    """sn, cn, dn and Jacobi's epsilon E(u) = int_0^u dn^2 from m1 = 1 - m,
    against mpmath at 30 digits, for m1 from 1e-16 to 1 and |u| <= 30 (past
    2 K(m) at m1 = 1e-16): to 1e-12 where scipy's ellipj, given m, is off by
    up to O(1) (m1 below its rounding)."""
    import mpmath as mp
    from scipy import special
    mp.mp.dps = 30
    rng = np.random.default_rng(5)
    u = rng.uniform(-30, 30, 40)
    m1 = 10 ** rng.uniform(-16, 0, 40)
    sn, cn, dn, am, E = pendulum._landen(u, m1)
    worst_scipy = 0.0
    for i in range(len(u)):
        m = 1 - mp.mpf(m1[i])
        ref = [float(mp.ellipfun(k, u[i], m=m)) for k in ("sn", "cn", "dn")]
        # E(u) = E(am(u) | m), am continuous: n half-periods and a remainder in [-K, K]
        n = mp.nint(u[i] / (2 * mp.ellipk(m)))
        am_ref = n * mp.pi + mp.asin(mp.ellipfun("sn", u[i] - 2 * n * mp.ellipk(m), m=m))
        E_ref = float(mp.ellipe(am_ref, m))
        assert np.max(np.abs(np.array([sn[i], cn[i], dn[i], E[i]]) - [*ref, E_ref])) <= 1e-12
        assert am[i] == pytest.approx(float(am_ref), abs=1e-12)
        worst_scipy = max(worst_scipy, abs(special.ellipj(u[i], 1 - m1[i])[0] - ref[0]))
    assert worst_scipy > 1e-3          # what the closed form no longer asks of scipy


def test_separatrix_is_refused_and_integrated():
    """On the homoclinic orbit (w^2 = F) the closed form refuses; ode.shoot
    then integrates, and says so."""
    phi, F = 1.9, 4.0
    fx, fy = F, 0.0            # beta = 0, so phi_pendulum = theta - pi
    theta = math.pi + 0.6
    kappa = 2.0 * math.sqrt(F - F * math.sin(0.3) ** 2)     # w^2 = F exactly
    *_, ok = pendulum.flow(theta, kappa, fx, fy, -1.0)
    assert not ok
    assert pendulum.shot([theta, kappa], 1, fx, fy, 1.0) is None
    shot = ode.shoot(phi, [kappa, fx, fy], 1e-12, free="kappa", theta_end=theta)
    assert shot.method == "integrate"
    ref = ode.shoot(phi, [kappa, fx, fy], 1e-12, free="kappa", theta_end=theta,
                    method="integrate")
    assert np.array_equal(shot.y0, ref.y0)


@pytest.mark.parametrize("support,mu,path", [("friction", 0.4, [0.0, 0.45]),
                                              ("pinned", None, [0.0, 0.3])])
def test_runs_agree_with_integrated_shots(support, mu, path):
    """A whole run shot in closed form equals the run shot by DOP853 to tol:
    snap location and the force at every waypoint."""
    tol = 1e-8
    ends = {"support": support} if mu is None else {"support": support, "mu": mu}
    scene = {"arch": {"phi_deg": 110}, "ends": ends, "load": {"path": path},
             "solver": {"tol": tol, "method": "shooting"}}
    a = run(scene)
    b = run({**scene, "solver": {**scene["solver"], "shots": "integrate"}})
    assert a.status == b.status == 0
    assert a.solver["shot_counts"]["closed"] > 0 and b.solver["shot_counts"]["closed"] == 0
    assert max(a.points["residual"]) <= tol
    ka = [e["kind"] for e in a.events]
    assert ka == [e["kind"] for e in b.events]
    for ea, eb in zip(a.events, b.events):
        for key in ("dy", "dy_snap", "P"):
            if key in ea:
                assert ea[key] == pytest.approx(eb[key], abs=10 * tol), (ea, eb)
    assert a.points["P"][-1] == pytest.approx(b.points["P"][-1], rel=10 * tol)
    assert a.points["dx"][-1] == pytest.approx(b.points["dx"][-1], abs=10 * tol)


@pytest.mark.parametrize("phi,ends,load,tol", [
    # a spring end's tail rolls onto the substrate
    (141.53883956526494, {"support": "spring", "k": 35.03307124710972},
     {"path": [0.0, 0.4467754277054891]}, 1e-8),
    # frictionless ends roll and their tips meet on the axis at once: the tails
    # beyond the contacts have no length when it starts
    (143.67032978425553, {"support": "frictionless"},
     {"path": [0.0, 0.28495630318175524], "indenter": "free"}, 1e-6),
])
def test_rolled_ends_agree_with_integrated_shots(phi, ends, load, tol):
    """Rolled tails and touching tips, every shot and shape integrated (a random
    sweep's scenes: under shots = "integrate" the zero-length tail of a roll that
    starts at the tip crashed the shape's integration). The two shot methods give
    the same events and the same path to tol. The frictionless arch under a free
    indenter sways first (dy = 0.0226): it is followed on its symmetric branch
    (``follow = "symmetric"``), where its ends roll."""
    scene = {"arch": {"phi_deg": phi}, "ends": ends, "load": load,
             "solver": {"tol": tol, "follow": "symmetric"}}
    a = run(scene)
    b = run({**scene, "solver": {**scene["solver"], "shots": "integrate"}})
    assert a.status == b.status == 0, b.message
    assert b.solver["shot_counts"]["closed"] == 0
    assert max(a.points["residual"]) <= tol and max(b.points["residual"]) <= tol
    assert [e["kind"] for e in a.events] == [e["kind"] for e in b.events]
    assert "rolling_contact" in [e["kind"] for e in b.events]
    for ea, eb in zip(a.events, b.events):
        assert ea["dy"] == pytest.approx(eb["dy"], abs=10 * tol), (ea, eb)
        assert ea["P"] == pytest.approx(eb["P"], abs=10 * tol * max(1.0, abs(ea["P"])))
    assert a.points["P"][-1] == pytest.approx(b.points["P"][-1], rel=10 * tol)
    assert a.points["dx"][-1] == pytest.approx(b.points["dx"][-1], abs=10 * tol)


def test_straight_unloaded_rod_is_refused_quietly():
    """kappa = 0 and F = 0 (w = 0): the closed form divides by its rate and refuses,
    without a floating-point warning; the integrator gives the straight rod."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert pendulum.shot([0.3, 0.0], 1, 0.0, 0.0, 1.0) is None
        shot = ode.shoot(1.0, [0.0, 0.0, 0.0], 1e-10, free="kappa", theta_end=0.3)
    assert shot.method == "integrate"
    assert np.allclose(shot.y0, [0.3, 0.0, -math.cos(0.3), math.sin(0.3)], atol=1e-12)


def test_a_deep_push_at_large_forces_agrees_with_integrated_shots(monkeypatch):
    """A 166 deg hinged arch pushed off-centre by a free indenter to P ~ 90: the
    hinge is pressed and the rod beside it lies down. On single shooting (the full
    arch's switch to pieces disabled) the closed form does every shot, with smaller
    difference steps where the map amplifies its inputs. The same push shot by
    DOP853, on the default multiple shooting past P ~ 70, gives the same events
    and the same end state to tol."""
    from elastica_bvp.elastica import full_arch
    tol = 1e-6
    scene = {"arch": {"phi_deg": 166.1308}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.56], "indenter": "free", "offset": -0.30513},
             "solver": {"tol": tol}}
    b = run({**scene, "solver": {**scene["solver"], "shots": "integrate"}})
    monkeypatch.setattr(full_arch, "PIECE_AMPLIFICATION", math.inf)
    a = run(scene)
    assert a.status == b.status == 0
    assert a.solver["shot_counts"]["integrate"] == 0 < a.solver["shot_counts"]["closed"]
    assert max(a.points["P"]) > 80
    assert "multiple shooting" in b.solver["methods_used"]

    def kinds(r):
        return [e for e in r.events if e["kind"] != "method_switch"]

    assert [e["kind"] for e in kinds(a)] == [e["kind"] for e in kinds(b)]
    for ea, eb in zip(kinds(a), kinds(b)):
        assert ea["dy"] == pytest.approx(eb["dy"], abs=10 * tol)
    assert a.points["P"][-1] == pytest.approx(b.points["P"][-1], rel=10 * tol)
    assert a.points["x_p"][-1] == pytest.approx(b.points["x_p"][-1], abs=10 * tol)
    assert max(a.points["residual"]) <= tol


def test_a_rod_lying_by_the_saddle_at_large_forces_is_shot_in_closed_form():
    """A 176.4 deg hinged arch under a free indenter (random_scenes, seed 142)
    pushed to P ~ 430: both hinges pressed, a rod lying beside one, multiple
    shooting past P ~ 90. Its pieces by the hinges lie within 1e-10 (median) of
    the separatrix, where the closed form refused and the integrator took over
    (to dy = 0.613, P ~ 2500: 44603 shots of 82081, and the run took about
    100 s against 60-70 s now). Now the closed form does every shot, and DOP853's
    independent re-check of every point (``verify``) finds each within tol;
    the events are those of the same push shot by DOP853 (``shots =
    "integrate"``), to 10 tol."""
    tol = 1e-6
    scene = {"arch": {"phi_deg": 176.44922717520387}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.575], "indenter": "free"}, "solver": {"tol": tol}}
    a = run(scene)
    assert a.status == 0, a.message
    assert a.solver["shot_counts"]["integrate"] == 0 < a.solver["shot_counts"]["closed"]
    assert "multiple shooting" in a.solver["methods_used"] and max(a.points["P"]) > 400
    assert max(a.points["residual"]) <= tol
    b = run({**scene, "solver": {"tol": tol, "shots": "integrate"}})
    assert [e["kind"] for e in a.events] == [e["kind"] for e in b.events]
    for ea, eb in zip(a.events, b.events):
        assert ea["dy"] == pytest.approx(eb["dy"], abs=10 * tol)
        assert ea["P"] == pytest.approx(eb["P"], abs=10 * tol * max(1.0, eb["P"]))
    assert a.points["P"][-1] == pytest.approx(b.points["P"][-1], rel=10 * tol)
