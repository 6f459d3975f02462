"""The exact elastica against the linear theory, the paper's Phi = 110 deg cases,
and tolerance honesty (tol vs tol/100, collocation vs shooting)."""
import math

import numpy as np
import pytest

from elastica_bvp import linear, run

DY_SMALL = 1e-5   # nonlinear correction there < 4e-4 at 20 deg (issue 3)
TOL = 1e-10


class UnitCircle:
    """G(u) = |u|^2 - 1 in two unknowns, unscaled: the engine's tests' curve."""
    scale = np.ones(2)
    residual_scale = np.ones(1)

    def residual_jacobian(self, u):
        return np.array([u @ u - 1.0]), 2.0 * u[None, :]


def scene(phi_deg, support, path, tol=TOL, method="shooting", **ends):
    return {"arch": {"phi_deg": phi_deg}, "ends": {"support": support, **ends},
            "load": {"path": list(path)}, "solver": {"method": method, "tol": tol}}


def end_slope(r):
    assert r.status == 0, r.message
    P, dy = r.points["P"][-1], r.points["dy"][-1]
    # the waypoint's row is at its control (to round-off; the bound is the
    # located point's, to tol in the scaled control dy / h)
    h = (1 - math.cos(r.scene.phi)) / r.scene.phi
    assert dy == pytest.approx(DY_SMALL, abs=TOL * h)
    return P / dy


@pytest.mark.parametrize("phi_deg", [20, 60, 110, 160])
def test_small_indentation_pinned_and_springs(phi_deg):
    phi = math.radians(phi_deg)
    r = run(scene(phi_deg, "pinned", [0, DY_SMALL]))
    assert end_slope(r) == pytest.approx(float(linear.K_pin(phi)), rel=1e-3)
    # on the pinned branch Fx/Fy -> -C_xy/C_xx
    ratio = r.points["fx"][-1] / r.points["fy"][-1]
    assert ratio == pytest.approx(float(linear.fx_over_fy_pinned(phi)), rel=1e-3, abs=1e-6)
    for k in (1.0, 100.0):
        r = run(scene(phi_deg, "spring", [0, DY_SMALL], k=k))
        assert end_slope(r) == pytest.approx(float(linear.K_el(phi, k)), rel=1e-3)
    r = run(scene(phi_deg, "frictionless", [0, DY_SMALL]))
    assert end_slope(r) == pytest.approx(float(linear.K_el(phi, 0.0)), rel=1e-3)


@pytest.mark.parametrize("phi_deg,mu", [(20, 0.5), (60, 0.2), (110, 0.2), (160, 0.05),
                                        (110, 0.4), (160, 0.3)])
def test_small_indentation_friction_picks_the_linear_phase(phi_deg, mu):
    phi = math.radians(phi_deg)
    r = run(scene(phi_deg, "friction", [0, DY_SMALL], mu=mu))
    phase = linear.phase(phi, mu)
    K = {"pinning": linear.K_pin(phi), "unfolding": linear.K_plus(phi, mu),
         "folding": linear.K_minus(phi, mu)}[phase]
    assert end_slope(r) == pytest.approx(float(K), rel=1e-3)
    state = r.points["state"][-1]
    assert state == {"pinning": "stuck", "unfolding": "slip_out", "folding": "slip_in"}[phase]


def test_110_mu02_unfolds_with_friction_saturated():
    r = run(scene(110, "friction", [0, 0.6], tol=1e-8, mu=0.2))
    assert r.status == 0, r.message
    pts = r.points
    slip = pts["state"][1:] == "slip_out"
    assert slip.all()
    ratio = np.abs(pts["fx"][1:] / pts["fy"][1:])
    assert np.max(np.abs(ratio - 0.2)) < 10 * 1e-8
    assert np.all(np.diff(pts["dx"]) > 0)            # ends move outward throughout
    assert not any(e["kind"] == "snap" for e in r.events)


def test_110_mu04_pinned_then_snaps_and_pinned_part_is_hinge_hinge():
    tol = 1e-8
    r = run(scene(110, "friction", [0, 0.2, 0.6], tol=tol, mu=0.4))
    assert r.status == 0, r.message
    snaps = [e for e in r.events if e["kind"] == "snap"]
    assert len(snaps) == 1
    s = snaps[0]
    assert s["P_after"] < s["P_before"] and s["dx_before"] == pytest.approx(0, abs=10 * tol)
    assert s["dx_after"] > 0.1
    pts = r.points
    dy = pts["dy"]
    before, after = dy < s["dy_snap"] - 1e-9, dy > s["dy_snap"] + 1e-9
    assert (pts["state"][before] == "stuck").all()
    assert np.all(np.abs(pts["dx"][before]) < 10 * tol)
    ratio = np.abs(pts["fx"] / np.where(pts["fy"] > 0, pts["fy"], np.nan))
    assert np.all(ratio[before][1:] <= 0.4 + 10 * tol)
    assert np.max(np.abs(ratio[after] - 0.4)) < 10 * tol      # slips at |Fx/Fy| = mu after
    # the snap starts where the hinge-hinge branch reaches |Fx/Fy| = mu: an independent run
    hh = run(scene(110, "pinned", [0, 0.2, s["dy_snap"]], tol=tol))
    assert hh.status == 0
    i = int(np.argmin(np.abs(hh.points["dy"] - 0.2)))
    j = int(np.argmin(np.abs(dy - 0.2)))
    assert pts["P"][j] == pytest.approx(hh.points["P"][i], rel=10 * tol)
    assert hh.points["P"][-1] == pytest.approx(s["P_before"], rel=10 * tol)
    assert abs(hh.points["fx"][-1] / hh.points["fy"][-1]) == pytest.approx(0.4, rel=10 * tol)


@pytest.mark.parametrize("method", ["shooting", "collocation"])
def test_tolerance_is_honest(method):
    tol = 1e-6
    path = [0, 0.15, 0.45]
    a = run(scene(110, "friction", path, tol=tol, method=method, mu=0.4))
    b = run(scene(110, "friction", path, tol=tol / 100, method=method, mu=0.4))
    for r in (a, b):
        assert r.status == 0, r.message
    fscale = 0.1 * float(linear.K_pin(math.radians(110)))    # the solver's force scale
    for w in path[1:]:
        Pa = a.points["P"][np.argmin(np.abs(a.points["dy"] - w))]
        Pb = b.points["P"][np.argmin(np.abs(b.points["dy"] - w))]
        assert abs(Pa - Pb) <= 10 * tol * max(abs(Pb), fscale)
    sa = [e for e in a.events if e["kind"] == "snap"][0]
    sb = [e for e in b.events if e["kind"] == "snap"][0]
    assert abs(sa["dy_snap"] - sb["dy_snap"]) <= 10 * tol
    assert abs(sa["P_after"] - sb["P_after"]) <= 10 * tol * max(sb["P_after"], fscale)


def test_collocation_and_shooting_agree():
    tol = 1e-8
    path = [0, 0.1, 0.3, 0.5]
    sh = run(scene(110, "friction", path, tol=tol, method="shooting", mu=0.4))
    co = run(scene(110, "friction", path, tol=tol, method="collocation", mu=0.4))
    assert sh.status == co.status == 0
    assert set(co.points["method"]) == {"collocation"}
    assert np.all(co.points["nodes"][1:] < 5000)         # the mesh is managed, not grown
    for w in path[1:]:
        i, j = (int(np.argmin(np.abs(r.points["dy"] - w))) for r in (sh, co))
        assert co.points["P"][j] == pytest.approx(sh.points["P"][i], rel=10 * tol)
        assert co.points["dx"][j] == pytest.approx(sh.points["dx"][i], abs=10 * tol)


def test_every_point_carries_evidence():
    r = run(scene(110, "friction", [0, 0.5], tol=1e-8, mu=0.4))
    assert np.all(np.isfinite(r.points["residual"]))
    assert np.max(r.points["residual"]) <= 1e-8
    x, y = r.shapes(0.3)
    assert x.shape == y.shape and abs(y[0]) < 1e-8 and abs(y[-1]) < 1e-8
    assert np.all(y >= -1e-8)         # no penetration of the substrate along this path


def test_force_control_folds_are_found_and_the_jump_is_honest():
    """A shallow hinged arch has a limit point in P. Under force control the run
    locates it as a fold, and the jump finds no landing before the indented
    point reaches the substrate: it stops there and says so."""
    tol = 1e-8
    r = run({"arch": {"phi_deg": 30}, "ends": {"support": "pinned"},
             "load": {"control": "force", "path": [0, 6, 8]}, "solver": {"tol": tol}})
    folds = [e for e in r.events if e["kind"] == "fold"]
    assert len(folds) == 1 and r.status == 2
    assert r.events[-1]["kind"] == "substrate_contact"
    assert r.events[-1]["dy"] == pytest.approx((1 - math.cos(math.radians(30))) / math.radians(30),
                                               abs=1e-6)
    f = folds[0]
    # independent check under displacement control: P(dy) has its maximum at the fold,
    # so P is even about it, P(dy_f -+ eps) = P_f - c eps^2 + O(eps^3)
    eps = 1e-3
    d = run({"arch": {"phi_deg": 30}, "ends": {"support": "pinned"},
             "load": {"path": [0, f["dy"] - eps, f["dy"] + eps]}, "solver": {"tol": tol}})
    Pm = d.points["P"][np.argmin(np.abs(d.points["dy"] - (f["dy"] - eps)))]
    Pp = d.points["P"][-1]
    c = (f["P"] - 0.5 * (Pm + Pp)) / eps**2
    assert c > 0
    assert abs(Pm - Pp) < 0.05 * c * eps**2 + 100 * tol   # odd part O(eps^3): the slope vanishes


def test_auto_hands_over_to_collocation_when_shooting_stalls(monkeypatch):
    """solver.method = auto: where the shooting corrector cannot converge, the
    collocation corrector continues from the last good point."""
    from elastica_bvp.numerics import continuation as cont

    orig = cont.Continuation.correct

    def stalling(self, u_pred, t):
        if not hasattr(self.p, "correct") and u_pred[2] > 4.0:   # fy > 4: pretend ill-conditioned
            return None
        return orig(self, u_pred, t)

    monkeypatch.setattr(cont.Continuation, "correct", stalling)
    tol = 1e-8
    r = run(scene(110, "pinned", [0, 0.2], tol=tol, method="auto"))
    assert r.status == 0, r.message
    assert [e["kind"] for e in r.events] == ["method_switch"]
    methods = r.points["method"]
    assert methods[0] == "shooting" and methods[-1] == "collocation"
    monkeypatch.setattr(cont.Continuation, "correct", orig)
    ref = run(scene(110, "pinned", [0, 0.2], tol=tol, method="shooting"))
    assert r.points["P"][-1] == pytest.approx(ref.points["P"][-1], rel=10 * tol)


@pytest.mark.parametrize("own_corrector", [False, True])
def test_a_point_the_problem_refuses_shrinks_the_step_instead_of_crashing(own_corrector):
    """The engine on the unit circle x^2 + y^2 = 1, with a problem that refuses to be
    evaluated (FloatingPointError: it cannot vouch for its accuracy) at converged
    points beyond y = 1/2. Newton's iterates are not converged (|G| > 1e-14), so the
    first refused evaluation is at the corrector's final update: Newton's residual
    check there, or, for a problem with a corrector of its own (projected exactly
    onto the circle here), the tangent's. Either way the step must fail and shrink,
    as a diverging corrector does, and the run end in a stall, never in the
    problem's exception."""
    from elastica_bvp.numerics.continuation import Continuation

    class Circle(UnitCircle):
        refuse_after = 0.5          # refuse every point with y > this

        def residual_jacobian(self, u):
            G = u @ u - 1.0
            if u[1] > self.refuse_after and abs(G) < 1e-14:
                raise FloatingPointError("refused")
            return np.array([G]), 2.0 * u[None, :]

    class OwnCorrector(Circle):
        def correct(self, u_pred, t, tol):
            return u_pred / np.linalg.norm(u_pred), {"iters": 1}

    prob = OwnCorrector() if own_corrector else Circle()
    eng = Continuation(prob, np.array([1.0, 0.0]), np.array([0.0, 1.0]), tol=1e-10,
                       ds=0.1, ds_min=1e-6, ds_max=0.2)
    with pytest.raises(Exception) as info:
        for _ in range(200):
            st = eng.step()
            assert st.point.u[1] <= Circle.refuse_after + 0.2
            assert abs(st.point.u @ st.point.u - 1.0) < 1e-9
    assert not isinstance(info.value, FloatingPointError)    # a stall, said as one


@pytest.mark.parametrize("tol", [1e-6, 1e-8, 1e-10])
def test_newton_converges_in_the_residual_not_only_in_the_step(tol):
    """G = A (x - y) with A = 1e6 (ill-conditioned, as a deep arch at large forces
    amplifies its end parameter) and a Jacobian 1 % off (as one computed to a finite
    tolerance is). Newton's steps shrink by 100x each, and a step below tol/10
    still leaves a residual A x step ~ 1e5 tol. The point returned must hold to
    tol/10 in its residual, evaluated here afresh."""
    from elastica_bvp.numerics.continuation import newton

    A = 1e6

    class Stiff:
        scale = np.ones(2)
        residual_scale = np.ones(1)

        def residual_jacobian(self, u):
            return np.array([A * (u[0] - u[1])]), 1.01 * A * np.array([[1.0, -1.0]])

    t = np.array([1.0, 1.0]) / math.sqrt(2.0)
    out = newton(Stiff(), np.array([1.0 + 1e-3, 1.0]), t, tol)
    assert out is not None
    u, iters, _ = out
    assert abs(A * (u[0] - u[1])) <= 0.1 * tol
    assert abs(t @ (u - np.array([1.0 + 1e-3, 1.0]))) <= 0.1 * tol     # on its hyperplane


@pytest.mark.parametrize("phi_deg,mu,K,top", [
    (110, 0.4, lambda phi: linear.K_pin(phi), 0.1),           # pinning: K_pin
    (60, 0.1, lambda phi: linear.K_plus(phi, 0.1), 0.1),      # unfolding: K_+(mu)
    (160, 0.1, lambda phi: linear.K_minus(phi, 0.1), 0.012),  # folding: K_-(mu), before
])                                                            # its sidesway at 0.0134
@pytest.mark.parametrize("shots", ["closed", "integrate"])
def test_the_stiffness_column_is_dP_ddy_along_the_path(phi_deg, mu, K, top, shots):
    """Each row's ``stiffness`` (from the continuation's tangent) against central
    differences of P from runs pushed to dy +- h (their error: h^2 P'''/6 and
    tol/h, below 1e-4 relative here). At the stress-free arch it is the slope of
    the path that leaves it, which is the linear theory's K of the phase (sympy's
    compliance matrix), to the shots' accuracy: 100 tol."""
    tol, h = 1e-8, 1e-4
    sc = scene(phi_deg, "friction", [0, top], tol=tol, method="auto", mu=mu)
    sc["solver"]["shots"] = shots
    r = run(sc)
    assert r.status == 0
    assert all(q.get("stiffness") is not None for q in r.points.rows)
    assert r.points.rows[0]["stiffness"] == pytest.approx(float(K(math.radians(phi_deg))),
                                                          rel=100 * tol)
    if shots == "closed":          # the differences once per scene: 2 runs per row
        for q in r.points.rows[1::2]:
            P = [run(dict(sc, load={"path": [0, q["dy"] + e]})).points.rows[-1]["P"]
                 for e in (-h, h)]
            assert q["stiffness"] == pytest.approx((P[1] - P[0]) / (2 * h), rel=1e-4)


@pytest.mark.parametrize("guarded", [True, False])
def test_a_step_over_two_roots_of_a_rate_event_is_shortened(guarded):
    """The engine on y = A sin(k lam), with the event "y stops rising" (the rate of
    y along the path, + to -: how a slipping end's slip_to_stick is detected).
    Small A keeps the tangent's turn far below the angle guard, so a long step
    can pass the maximum at lam = pi/(2k) and the minimum after it, and the rate
    has one sign at both of its ends: the sign test alone misses the event (the
    unguarded run shows it), which in a snap's search meant jumping to another
    part of the slip branch. With the event's quantity y given (``of``), y falling
    over a step at whose two ends it rises shortens the step, and the event is
    found at the first maximum, to tol."""
    from elastica_bvp.numerics.continuation import Continuation, Event

    A, k, tol = 1e-3, 20.0, 1e-10

    class Wave:
        scale = np.ones(2)
        residual_scale = np.ones(1)

        def residual_jacobian(self, u):
            y, lam = u
            return (np.array([y - A * math.sin(k * lam)]),
                    np.array([[1.0, -A * k * math.cos(k * lam)]]))

    rate = Event("top", lambda u, t: t[0], -1, of=(lambda u: u[0]) if guarded else None)
    eng = Continuation(Wave(), np.array([0.0, 0.0]), np.array([0.0, 1.0]), tol=tol,
                       ds=0.3, ds_min=1e-8, ds_max=0.5, events=[rate], detect_folds=False)
    lam = None
    for _ in range(50):
        st = eng.step()
        if st.event == "top":
            lam = st.point.u[1]
            break
    if guarded:
        assert lam == pytest.approx(math.pi / (2 * k), abs=10 * tol)
    else:
        assert lam is None or lam > 2 * math.pi / k     # the first maximum passed unseen


def test_a_step_over_two_folds_is_shortened():
    """The engine on the S-curve lam = y^3 - a y (a = 0.6), started left of it at
    y = -0.5 and stepping 0.96 along y: the step ends just past the second fold,
    where the control rises again, as it does at the start, and the tangent has
    turned by 0.11 rad only (below the angle guard), so the fold test's sign
    alone sees no fold. The control fell over the step, and that shortens it: the
    first fold is found at y = -sqrt(a/3), lam = 2 a sqrt(a/3) / 3, to tol."""
    from elastica_bvp.numerics.continuation import Continuation

    a, tol = 0.6, 1e-10

    class S:
        scale = np.ones(2)
        residual_scale = np.ones(1)

        def residual_jacobian(self, u):
            y, lam = u
            return np.array([lam - y ** 3 + a * y]), np.array([[a - 3 * y ** 2, 1.0]])

    y0 = -0.5
    u0 = np.array([y0, y0 ** 3 - a * y0])
    ds = 0.96 * math.hypot(1.0, 3 * y0 ** 2 - a)     # the predictor reaches y = 0.46
    eng = Continuation(S(), u0, np.array([1.0, 0.0]), tol=tol, ds=ds, ds_min=1e-8, ds_max=ds)
    st = eng.step()
    while st.event is None:
        assert st.point.u[0] < -math.sqrt(a / 3) + 1e-9     # no step past the first fold
        st = eng.step()
    assert st.event == "fold"
    y, lam = st.point.u
    assert y == pytest.approx(-math.sqrt(a / 3), abs=1e-4)   # tol in arclength: sqrt at a fold
    assert lam == pytest.approx(2 * a * math.sqrt(a / 3) / 3, abs=10 * tol)


@pytest.mark.parametrize("guarded", [True, False])
def test_a_step_across_the_neck_between_two_branches_is_shortened(guarded):
    """The engine on the level set x^2 - y^2 = c (c = 0.01, the control y): two
    branches x = +-sqrt(y^2 + c), a neck 2 sqrt(c) wide between them, as the slip
    branch's components near the pinning boundary are (two pieces of fx = -mu fy
    near its saddle). Started on x > 0 at y = -1, a long step goes straight on
    along the asymptote x = -y and lands on the other branch, where the tangent
    is the same as before: the angle guard cannot see it. The bordered
    determinant det [J; t] has the other sign there, and that shortens the step
    (``guard_necks``): the run turns with its branch and keeps x = sqrt(y^2 + c),
    to the corrector's tol. The unguarded run shows the jump."""
    from elastica_bvp.numerics.continuation import Continuation

    c, tol = 1e-2, 1e-10

    class Hyperbola:
        scale = np.ones(2)
        residual_scale = np.ones(1)

        def residual_jacobian(self, u):
            x, y = u
            return np.array([x * x - y * y - c]), np.array([[2 * x, -2 * y]])

    u0 = np.array([math.sqrt(1 + c), -1.0])
    eng = Continuation(Hyperbola(), u0, np.array([-1.0, 1.0]), tol=tol, ds=2.0,
                       ds_min=1e-8, ds_max=2.0, guard_necks=guarded)
    xs = []
    while eng.point.u[1] < 1.0:
        st = eng.step()
        assert st.event is None           # y rises on both branches: no fold
        xs.append(st.point.u[0])
        x, y = st.point.u
        assert abs(x * x - y * y - c) <= 10 * tol
    if guarded:
        assert min(xs) > 0.0 and len(xs) > 2
    else:
        assert xs[0] < 0.0                  # the first step landed on the other branch


@pytest.mark.parametrize("offset", [-1e-13, 0.0, 1e-13])
def test_events_whose_roots_coincide_fire_one_after_the_other(offset):
    """The engine on the unit circle, from (1, 0) with the control y rising, and a
    user event x = offset: its root is the fold's, (0, 1), to round-off. The
    located point lies past the earliest root by up to tol, so the other event
    has changed sign there too; taken at that point, its change was lost (at a
    sidesway branch's return to its branch point the fold went unseen, and the
    path went on round the mirror image against the loading). Both must fire,
    one step after the other, at (0, 1) to tol, whichever is located first."""
    from elastica_bvp.numerics.continuation import Continuation, Event

    tol = 1e-10
    eng = Continuation(UnitCircle(), np.array([1.0, 0.0]), np.array([0.0, 1.0]), tol=tol,
                       ds=0.1, ds_min=1e-8, ds_max=0.2,
                       events=[Event("x_zero", lambda u, t: u[0] - offset, 0)])
    fired = []
    for _ in range(100):
        st = eng.step()
        if st.event:
            fired.append((st.event, st.point.u.copy(), st.also))
        if len(fired) == 2 or st.point.u[0] < -0.5:
            break
    assert sorted(name for name, _, _ in fired) == ["fold", "x_zero"]
    for _, u, _ in fired:
        assert np.allclose(u, [0.0, 1.0], atol=1e-4)     # tol in arclength: sqrt at a fold
        assert abs(u[0]) <= 10 * tol                        # the arclength is x there


def test_an_event_located_where_the_corrector_fails_near_its_root_closes_on_that_zone():
    """Near a branch point J is singular, and at a tight tol Newton fails within a
    small zone around it. The event's location used to stop where a point and
    the bracket's midpoint both failed, and return the far end of the bracket,
    often the step's own (a branch point reported 3.6e-5 in dy past the true
    one at tol 1e-9). The engine on the unit circle, with an event at y = 0.7
    and a problem that refuses converged points with y in (0.699, 0.703): the
    location must close on that zone (it ended 0.009-0.018 past the root)."""
    from elastica_bvp.numerics.continuation import Continuation, Event

    root, below, above = 0.7, 1e-3, 3e-3

    class Circle(UnitCircle):
        def residual_jacobian(self, u):
            G = u @ u - 1.0
            if root - below < u[1] < root + above and abs(G) < 1e-13:
                raise FloatingPointError("refused")
            return np.array([G]), 2.0 * u[None, :]

    found = []
    for ds in (0.05, 0.1, 0.2, 0.3):      # the steps fall on the root in different places
        eng = Continuation(Circle(), np.array([1.0, 0.0]), np.array([0.0, 1.0]), tol=1e-12,
                           ds=ds, ds_min=1e-9, ds_max=ds,
                           events=[Event("y_root", lambda u, t: u[1] - root, 1)])
        for _ in range(200):
            st = eng.step()
            if st.event == "y_root":
                found.append(st)
                break
    assert len(found) == 4
    for st in found:
        y = st.point.u[1]
        assert root + above <= y <= root + 2 * above     # past the root, just beyond the zone
        # and it says so: the bracket it could not close, its ends corrected points
        # on either side of the zone, the root between them
        pa, pb, width, secant = st.within
        assert pb is st.point
        # (closed on the zone from each side to within its width)
        assert root - (below + above) <= pa.u[1] <= root - below < root + above <= pb.u[1]
        for p in (pa, pb):
            assert abs(p.u @ p.u - 1.0) <= 1e-12
        # the width is in the step's own arclength (along its base's tangent): at
        # most the arc between them, and near their chord on a step this short
        arc = np.arcsin(pb.u[1]) - np.arcsin(pa.u[1])
        assert 0.99 * np.linalg.norm(pb.u - pa.u) <= width <= arc * (1 + 1e-12)
        # the event's function is y itself, linear along the chord: the secant
        # puts the root at y = 0.7 (to round-off)
        assert pa.u[1] + secant * (pb.u[1] - pa.u[1]) == pytest.approx(root, abs=1e-12)


def test_an_event_located_to_tol_has_no_bracket():
    """The engine on the unit circle from (1, 0), an event at y = 0.7 and no zone
    where the corrector fails: located to tol, with no bracket reported (the
    test above's counterpart), at asin(0.7) in arclength to tol."""
    from elastica_bvp.numerics.continuation import Continuation, Event

    tol = 1e-10
    eng = Continuation(UnitCircle(), np.array([1.0, 0.0]), np.array([0.0, 1.0]), tol=tol,
                       ds=0.1, ds_min=1e-9, ds_max=0.1,
                       events=[Event("y_root", lambda u, t: u[1] - 0.7, 1)])
    for _ in range(200):
        st = eng.step()
        if st.event == "y_root":
            break
    assert st.event == "y_root" and st.within is None
    assert np.arctan2(*st.point.u[::-1]) == pytest.approx(np.arcsin(0.7), abs=2 * tol)


@pytest.mark.parametrize("crossed", [False, True])
def test_an_event_already_past_at_the_start_fires_at_once_where_asked(crossed):
    """A directional event on its triggered side at the start, beyond the disarm
    margin (a unilateral gap already negative where a model starts: an overlap).
    Named in ``crossed_at_start`` it fires in the first step, located at the
    start to tol; not named, it never fires (the engine takes the start to lie
    on its untriggered side): the unit circle from (1, 0), the gap -0.01 - y."""
    from elastica_bvp.numerics.continuation import Continuation, Event

    tol = 1e-10
    eng = Continuation(UnitCircle(), np.array([1.0, 0.0]), np.array([0.0, 1.0]), tol=tol,
                       ds=0.1, ds_min=1e-9, ds_max=0.1,
                       events=[Event("gap", lambda u, t: -0.01 - u[1], -1)],
                       crossed_at_start=("gap",) if crossed else ())
    fired = [st for st in (eng.step() for _ in range(10)) if st.event == "gap"]
    if not crossed:
        assert fired == []
        return
    assert len(fired) == 1 and fired[0].point.u[1] == pytest.approx(0.0, abs=2 * tol)


@pytest.mark.parametrize("scale_free", [False, True])
def test_a_tiny_determinant_near_a_start_fires_unless_the_start_is_on_its_root(scale_free):
    """An event of no scale of its own, 1e-9 (y - 0.3) on the unit circle (a
    determinant can be that small all along: 2e-5 on a soft-spring arch), from
    a start 0.1 short of its root and from one on it (to round-off). In raw
    units both starts are within the disarm margin (100 tol = 1e-8): disarmed,
    the event arms again only where it is 1e-8 off zero, past its root, which
    goes unseen. Scale-free, its margin is 100 tol of arclength: from short of
    the root it fires there (y = 0.3 to tol), and from the root it starts with
    the sign it takes ahead and does not fire."""
    from elastica_bvp.numerics.continuation import Continuation, Event

    tol, root = 1e-10, 0.3
    fired = {}
    for y0 in (0.2, root + 1e-13):
        eng = Continuation(UnitCircle(), np.array([math.sqrt(1 - y0 * y0), y0]),
                           np.array([0.0, 1.0]), tol=tol, ds=0.05, ds_min=1e-9, ds_max=0.05,
                           events=[Event("det", lambda u, t: 1e-9 * (u[1] - root), 0,
                                         scale_free=scale_free)])
        steps = [eng.step() for _ in range(40)]
        assert steps[-1].point.u[1] > 0.7           # well past the root
        fired[y0] = [st.point.u[1] for st in steps if st.event == "det"]
    assert fired[root + 1e-13] == []
    if not scale_free:
        assert fired[0.2] == []
        return
    assert len(fired[0.2]) == 1 and fired[0.2][0] == pytest.approx(root, abs=2 * tol)


@pytest.mark.parametrize("y0", [-0.8, -0.4475])
def test_a_fold_on_a_path_almost_flat_in_its_control_is_seen_from_any_start(y0):
    """The S-curve lam = eps (y^3 - a y), eps = 1e-5: the control's component of
    the unit tangent is below 1e-5 all along, under the disarm margin in raw
    units (100 tol = 1e-4 at tol 1e-6), so from a start off its folds the fold
    event never armed and both folds went unseen (a sway's start a step off its
    branch point, dy's rate -6.5e-6 there: a 140.9 deg arch's fold 1.9e-6 on in
    dy, seen at tol 1e-9 and missed at 1e-6). The fold event is scale-free: its
    margin is 100 tol of arclength. From y = -0.8, and from a start 3e-4 short of
    the first fold (3 margins), both folds are found at y = -+sqrt(a/3), to tol."""
    from elastica_bvp.numerics.continuation import Continuation

    a, eps, tol = 0.6, 1e-5, 1e-6

    class S:
        scale = np.ones(2)
        residual_scale = np.ones(1)

        def residual_jacobian(self, u):
            y, lam = u
            return (np.array([lam - eps * (y ** 3 - a * y)]),
                    np.array([[-eps * (3 * y ** 2 - a), 1.0]]))

    eng = Continuation(S(), np.array([y0, eps * (y0 ** 3 - a * y0)]), np.array([1.0, 0.0]),
                       tol=tol, ds=0.05, ds_min=1e-9, ds_max=0.05)
    folds = []
    while eng.point.u[0] < 0.8:
        st = eng.step()
        if st.event == "fold":
            folds.append(st.point.u[0])
    assert folds == pytest.approx([-math.sqrt(a / 3), math.sqrt(a / 3)], abs=10 * tol)


def test_an_event_disarmed_at_its_start_is_located_at_its_next_root_not_the_start():
    """A margin that starts at its root (a contact just entered: a rolled tail's
    unroll margin is 0 at the roll), grows, and turns back to cross zero at
    arclength c within the first step (0.02): d (c - d) - 1e-12 on the unit
    circle, d the arclength from the start, its round-off below zero right at
    the start. Disarmed there, the start's value is a sign (1e-300): the secant
    through it pointed at the start, and where the rounding of that step put it
    a hair past the start, the margin's round-off there closed the bracket on
    the start itself (c = 0.009 of these; a 158.1 deg spring arch "unrolled"
    3.5e-18 past its roll at tol 1e-6). The crossing is at c, to tol."""
    from elastica_bvp.numerics.continuation import Continuation, Event

    tol, y0 = 1e-6, 0.1
    a0 = math.atan2(y0, math.sqrt(1 - y0 * y0))
    for c in np.linspace(0.002, 0.012, 41):
        def margin(u, t, c=c):
            d = math.atan2(u[1], u[0]) - a0
            return d * (c - d) - 1e-12
        eng = Continuation(UnitCircle(), np.array([math.sqrt(1 - y0 * y0), y0]),
                           np.array([0.0, 1.0]), tol=tol, ds=0.02, ds_min=1e-9, ds_max=0.02,
                           events=[Event("margin", margin, -1)])
        st = eng.step()
        assert st.event == "margin"
        assert math.atan2(st.point.u[1], st.point.u[0]) - a0 == pytest.approx(c, abs=2 * tol)



@pytest.mark.parametrize("floor", [0.0, 1e-7])
def test_a_rate_within_its_floor_has_no_sign_and_a_real_root_is_still_located(floor):
    """Two directional events on the unit circle from (1, 0), counterclockwise:
    a "rate" of round-off size whose sign flips along the way, 1e-9 sin(300 a)
    (a slide come to rest: its rate 1e-14, its sign the solve's), and a real
    root, x - 0.5 at a = pi/3. With a floor (Event.floor, 1e-7) the first never
    fires, and the second is located at its root to tol all the same; without
    one, the first fires at a sign flip of round-off."""
    from elastica_bvp.numerics.continuation import Continuation, Event

    tol = 1e-10
    noise = Event("noise", lambda u, t: 1e-9 * math.sin(300 * math.atan2(u[1], u[0])), -1,
                  floor=floor)
    real = Event("real", lambda u, t: u[0] - 0.5, -1, floor=floor)
    fired = {}
    for ev in (noise, real):
        eng = Continuation(UnitCircle(), np.array([1.0, 0.0]), np.array([0.0, 1.0]), tol=tol,
                           ds=0.05, ds_min=1e-9, ds_max=0.05, events=[ev])
        steps = [eng.step() for _ in range(40)]
        fired[ev.name] = [math.atan2(st.point.u[1], st.point.u[0]) for st in steps
                          if st.event == ev.name]
    assert fired["real"][0] == pytest.approx(math.pi / 3, abs=2 * tol)
    assert (fired["noise"] == []) == bool(floor)


def test_newton_stops_at_the_round_off_floor_of_its_steps_when_it_lies_within_tol():
    """0.01 (|u|^2 - 1) = 0 with a residual noise of +-8e-12 (a closed-form shot's
    at P ~ 700): the bordered solve amplifies it 50-fold, so Newton's steps stop
    shrinking at 8e-10, above tol/10 at tol 1e-9, and so does the residual. It
    used to iterate on to MAX_NEWTON and fail, and the step size shrank until
    the run stalled (a 127.6 deg hinged arch at tol 1e-9). Where it would fail
    so, with its steps at most tol and no longer shrinking and its residual
    below tol/10 and no longer falling, it now returns that point; the point is
    on the circle to tol, as the noise-free equation says. (Near a singular
    point the steps stop shrinking while the residual still falls: no floor;
    test_full_arch's release onto a stretch unstable to sidesway meets one.)"""
    from elastica_bvp.numerics.continuation import newton

    class NoisyCircle:
        scale = np.ones(2)
        residual_scale = np.ones(1)

        calls = 0

        def residual_jacobian(self, u):
            # round-off's: of no size a step can follow (its sign turns each call)
            self.calls += 1
            noise = 0.8e-11 * (-1) ** self.calls
            return np.array([0.01 * (u @ u - 1.0) + noise]), 0.02 * u[None, :]

    tol = 1e-9
    a = 0.3
    t = np.array([-math.sin(a), math.cos(a)])
    for off in (1e-4, 1e-6):
        u_pred = (1 + off) * np.array([math.cos(a), math.sin(a)])
        out = newton(NoisyCircle(), u_pred, t, tol)
        assert out is not None
        u, iters, _ = out
        assert abs(math.hypot(*u) - 1.0) <= tol and iters <= 6
        assert abs(0.01 * (u @ u - 1.0)) <= 0.1 * tol

class NoisyPitchfork:
    """G(y, lam) = y (lam - y^2) + noise: a pitchfork at the origin, symmetric
    under y -> -y, whose residual carries a random 1e-13 on every call, as a
    shot's integration error does. On the branch y = 0 near lam = 0 an
    unrestricted Newton step in y is that noise over lam."""
    scale = np.ones(2)
    residual_scale = np.ones(1)

    def __init__(self, fixed):
        self.fixed, self.rng = fixed, np.random.default_rng(0)

    def residual_jacobian(self, u):
        y, lam = u
        G = y * (lam - y * y) + 1e-13 * self.rng.standard_normal()
        return np.array([G]), np.array([[lam - 3 * y * y, y]])

    def symmetry_rows(self, u, t):
        return np.array([[1.0, 0.0]]) if self.fixed else None

    @staticmethod
    def symmetrized(w):
        return np.array([0.0, w[1]])


def test_fixed_rows_keep_newton_on_the_symmetric_branch_through_its_branch_point():
    """The symmetric branch y = 0 of a noisy pitchfork, corrected at lam = 1e-6,
    next to its branch point, at tol 1e-9. Without fixed rows Newton's step in y
    is the noise over lam (~1e-7, above tol/10 at every iteration) and it fails;
    held to R w = 0 (y = 0) it converges on the branch in one step. Independent
    check: the symmetric branch itself (y = 0 exactly, lam as the arclength
    constraint puts it), and its tangent there, (0, 1), where J = [lam, 0]'s null
    space is two-dimensional at the branch point."""
    from elastica_bvp.numerics.continuation import newton, tangent
    t = np.array([0.0, 1.0])
    u_pred = np.array([3e-12, 1e-6])
    assert newton(NoisyPitchfork(fixed=False), u_pred, t, 1e-9) is None
    u, iters, _ = newton(NoisyPitchfork(fixed=True), u_pred, t, 1e-9)
    assert u[0] == 0.0 and u[1] == pytest.approx(1e-6, abs=1e-15)
    assert iters <= 2
    at_branch_point = tangent(NoisyPitchfork(fixed=True), np.array([0.0, 0.0]),
                              np.array([0.3, 1.0]) / np.hypot(0.3, 1.0))
    assert at_branch_point == pytest.approx(t, abs=1e-15)



SPRING_TWIN = {"arch": {"phi_deg": 132.56732264703084},
               "ends": {"support": "spring", "k": 1.0857745196650233}}


@pytest.mark.parametrize("method", ["shooting", "collocation"])
def test_each_waypoint_is_reached_at_its_own_control(method):
    """The engine locates a waypoint as any event, to tol of scaled arclength, so
    the located point's control can be off the waypoint by that much. A spring
    arch (132.6 deg, k = 1.09, free indenter) pushed from rest to dy = 0.00233
    ended 4.9e-8 short at tol 1e-6, and with its stiffness of 130 there, its P
    was 2.1e-5 (21 tol) off P at the waypoint. The row there is now put at the
    waypoint's control by one solve at fixed control: to round-off on shooting,
    to its boundary conditions' tol on collocation (solve_bvp's bc_tol, in the
    control's scale dy/h). Pushed to 0.00233 and released to 0.001 (an elastic
    path, no branch point on it), each waypoint has its row, and that row's P
    is the arch's at the row's dy solved at tol 1e-11 (an independent, tighter
    run), to 10 tol."""
    tol = 1e-6
    path = [0.0, 0.002330526125281618, 0.001]
    r = run({**SPRING_TWIN, "load": {"path": path, "indenter": "free"},
             "solver": {"tol": tol, "method": method}})
    assert r.status == 0, r.message
    assert not r.events
    dy = np.asarray(r.points["dy"])
    phi = r.scene.phi
    reach = 1e-12 if method == "shooting" else tol * (1 - math.cos(phi)) / phi
    for w in path[1:]:
        (i,) = np.flatnonzero(np.abs(dy - w) <= reach)
        tight = run({**SPRING_TWIN, "load": {"path": [0.0, dy[i]], "indenter": "free"},
                     "solver": {"tol": 1e-11}})
        assert tight.status == 0 and tight.points["dy"][-1] == pytest.approx(dy[i], abs=1e-13)
        assert r.points["P"][i] == pytest.approx(tight.points["P"][-1], rel=10 * tol)
        assert r.points["residual"][i] <= tol
    if method == "collocation":
        assert np.all(np.isfinite(r.points["nodes"][1:]))    # each row says its mesh
