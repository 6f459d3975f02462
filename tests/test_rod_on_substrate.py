"""An arm's rod held on the substrate between its end and the load point
(elastica/rod_on_substrate.py), where the run used to stop at the touch.

Three scenes: a 172 deg clamped arch, centred (the rods beside both clamps come
down outside them; the half arch hands over to the full); the same arch pushed
off centre (one rod, e/R = -1); and a 90 deg hinged arch under a free indenter,
whose swayed left arm is laid down toward the centre (the rod's angle there 0,
not pi). Each is pushed and released. Checked against what the model does not
solve for:

* virtual work: the bending energy's rate equals the work of P (and of a free
  indenter's Q = 0); a frictionless point contact and the supports do none;
* on dense DOP853 shapes: the rod on the substrate at the contact's arc length
  and flat there, above the substrate everywhere else, and the end where its
  support holds it;
* released at the first held row's dy, the free arch would put the rod through
  the substrate;
* the conservative loop retraces itself, and the rod leaves the substrate where
  it touched;
* the Jacobian against central differences of the residual.
"""

import numpy as np
import pytest

from elastica_bvp import run
from elastica_bvp.elastica.rod_on_substrate import FullArchRodOnSubstrate
from elastica_bvp.numerics.continuation import newton
from test_folding import _dense_arms, _virtual_work_gap
from test_held_jacobians import _jacobian_gap, _off

TOL = 1e-8
CLAMPED = {"arch": {"phi_deg": 172.0}, "ends": {"support": "clamped"},
           "load": {"path": [0.0, 0.45, 0.0]}, "solver": {"tol": TOL}}
OFF_CENTRE = {"arch": {"phi_deg": 172.0}, "ends": {"support": "clamped"},
              "load": {"path": [0.0, 0.3, 0.0], "offset": -1.0}, "solver": {"tol": TOL}}
SWAYED = {"arch": {"phi_deg": 90.0}, "ends": {"support": "pinned"},
          "load": {"path": [0.0, 0.6, 0.0], "indenter": "free"}, "solver": {"tol": TOL}}
SCENES = {"clamped": CLAMPED, "off_centre": OFF_CENTRE, "swayed": SWAYED}


@pytest.fixture(scope="module", params=list(SCENES))
def loop(request):
    r = run(SCENES[request.param])
    assert r.status == 0, r.message
    return request.param, r


def _held(r):
    return [(p, u, row) for (p, u), row in zip(r._states, r.points.rows)
            if isinstance(p, FullArchRodOnSubstrate)]


def test_the_touch_is_held_and_released_where_it_came(loop):
    name, r = loop
    kinds = [e["kind"] for e in r.events]
    assert kinds.count("substrate_contact") == 1 and kinds.count("substrate_release") == 1
    touch = r.events[kinds.index("substrate_contact")]
    free = r.events[kinds.index("substrate_release")]
    assert touch["followed"] and touch["ends"] == "rod on substrate"
    assert touch["end"] == {"clamped": "both", "off_centre": "left", "swayed": "left"}[name]
    assert free["end"] == touch["end"]
    # a conservative arch: the rod leaves the substrate on the way back where it
    # touched on the way out (the touch is Newton's, N = 0, not a sampled one)
    assert free["dy"] == pytest.approx(touch["dy"], abs=1e-6)
    held = _held(r)
    assert len(held) >= 10
    top = int(np.argmax([row["dy"] for _, _, row in held]))
    for p, u, row in held:
        for end in p._contacts():
            assert row[f"N_substrate_{end}"] >= -TOL * p.fh
    # the push grows on the way out, and the load is the reactions' and the pushes'
    out = [row for _, _, row in held[:top + 1]]
    ends = held[0][0]._contacts()
    for e in ends:
        N = [row[f"N_substrate_{e}"] for row in out]
        assert np.all(np.diff(N) > 0), name
    for p, u, row in held:
        o = p.observe(u)
        assert o["P"] == pytest.approx(o["fy_left"] + o["fy_right"] + sum(
            o[f"N_substrate_{e}"] for e in p._contacts()), abs=1e-12)


def test_a_centred_arch_hands_over_from_the_half_arch_and_stays_mirror_symmetric():
    r = run(CLAMPED)
    models = [row["model"] for row in r.points.rows]
    assert models[0] == "half" and "full" in models
    for p, u, row in _held(r):
        assert p.substrate_contacts == frozenset({"left", "right"})
        assert row["N_substrate_left"] == pytest.approx(row["N_substrate_right"],
                                                        abs=10 * TOL * p.f)
        assert row["s_substrate_left"] == pytest.approx(-row["s_substrate_right"], abs=1e-6)
        assert p.is_mirror_symmetric(u, 1e-6)


def test_every_held_row_balances_virtual_work(loop):
    name, r = loop
    held = _held(r)
    for p, u, _ in held[::max(1, len(held) // 12)]:
        assert _virtual_work_gap(p, u) <= 1e-6, name


def test_on_dense_shapes_the_rod_rests_on_the_substrate(loop):
    name, r = loop
    held = _held(r)
    for p, u, row in (held[0], held[len(held) // 2], held[-1]):
        arms = _dense_arms(p, u)
        for end, (s, pts) in arms.items():
            lowest = float(np.min(pts[:, 1]))
            if end not in p.substrate_contacts:
                # the free arm is clear, down to its own end
                assert np.all(pts[s < s[-1] - 0.02, 1] > 1e-4), (name, end)
                continue
            j = p._contact_index(end)
            i = int(np.argmin(np.abs(s - u[j])))
            assert s[i] == pytest.approx(u[j], abs=1e-12)        # the contact is a sample
            # on the substrate there, flat (a tangent contact), and above it elsewhere
            assert abs(pts[i, 1]) <= 1e-9, (name, end)
            slope = (pts[i + 1, 1] - pts[i - 1, 1]) / np.hypot(*(pts[i + 1] - pts[i - 1]))
            assert abs(slope) <= 1e-6, (name, end)
            assert lowest >= -1e-9, (name, end)
            apart = np.abs(s - u[j]) > 0.02
            assert np.all(pts[apart & (s < s[-1] - 0.02), 1] > 0.0), (name, end)
            # the end stays where its support holds it: on the substrate, at x0
            sign = 1.0 if end == "right" else -1.0
            assert pts[-1] == pytest.approx([sign * p.x0, 0.0], abs=1e-9), (name, end)
        # both arms leave the same load point
        assert np.allclose(arms["left"][1][0], arms["right"][1][0], atol=1e-9)


def test_released_at_the_touch_the_rod_would_cross_the_substrate(loop):
    """The free arch, Newton-solved at the dy of a held row a little past the
    touch (each held rod released), dips below the substrate (dense shapes)."""
    name, r = loop
    held = _held(r)
    p, u, row = held[min(3, len(held) - 1)]
    free, v = p, u
    for end in p._contacts():
        free, v = free.released(v, end)
    t = np.zeros(len(v))
    t[-1] = 1.0
    v = np.array(v, dtype=float)
    out = newton(free, v, t, TOL)
    assert out is not None
    w = out[0]
    assert free.observe(w)["dy"] == pytest.approx(row["dy"], abs=1e-9)
    lowest = min(float(np.min(pts[:, 1])) for _, pts in _dense_arms(free, w).values())
    assert lowest < -1e-6, name


def test_the_conservative_loop_retraces_itself(loop):
    """At held rows of the way back, the P of a fresh push to the same dy, to 100
    tol: clamps, hinges and frictionless contacts store or pass on all the work."""
    name, r = loop
    held = _held(r)
    dys = [row["dy"] for _, _, row in held]
    top = int(np.argmax(dys))
    back = [row for _, _, row in held[top + 1:]]
    assert back
    scene = SCENES[name]
    for row in (back[0], back[len(back) // 2]):
        pushed = run(dict(scene, load=dict(scene["load"], path=[0.0, row["dy"]])))
        assert pushed.points.rows[-1]["P"] == pytest.approx(row["P"], abs=100 * TOL * (1 + row["P"]))


def test_the_jacobian_is_the_residuals_derivative(loop):
    name, r = loop
    held = _held(r)
    p, u, _ = held[len(held) // 2]
    assert _jacobian_gap(p, u) <= 1e-5, name
    assert _jacobian_gap(p, _off(p, u, 3)) <= 1e-5, name


def test_the_swayed_arm_lies_toward_the_centre():
    """The 90 deg hinged arch sways (branch point, free indenter) and its left arm
    comes down running inward: the rod's angle at the contact is 0 in the end's
    frame, where beside a clamp it is pi (it runs outward)."""
    sw, cl = run(SWAYED), run(CLAMPED)
    assert [e["kind"] for e in sw.events][0] == "branch_point"
    assert _held(sw)[0][0].touch_angles == {"left": 0.0}
    assert _held(cl)[0][0].touch_angles == {"right": np.pi, "left": np.pi}
    # inward of the end: between the centre and the left hinge
    p, u, row = _held(sw)[0]
    x = p.contact_point(u, "left")["x"]
    assert -p.x0 < x < 0.0


@pytest.mark.parametrize("s, said", [(0.5, "it touches the substrate a second time"),
                                     (None, "a line contact")])
def test_a_held_arm_that_touches_again_stops_and_says_which(s, said):
    """No scene of the tests or sweeps brings a held arm down a second time, or its
    contact's curvature through zero (a line contact), so the driver is asked
    directly, at a held state of the centred clamped arch with the located point
    put on the right arm: away from its contact, and at it. The run stops
    (status 2), the message names the arm and which it is, and the event is
    the substrate contact's, not followed."""
    from elastica_bvp.protocol import Driver
    r = run(CLAMPED)
    p, u, row = _held(r)[2]
    at = row["s_substrate_right"] if s is None else s
    where = {"s": at, "x": 0.2, "y": 0.0}
    drv = Driver(p, [0.0, 0.45], TOL)
    p.contact_where = lambda v, kind, n=121: where       # the located point, put there
    assert drv._hold_rod(p, u, 1.0) == (p, u, None, True)
    assert drv.status == 2
    assert "The right arm's rod is held on the substrate already" in drv.message
    assert said in drv.message
    ev = drv.events[-1]
    assert ev["kind"] == "substrate_contact" and ev["end"] == "right" and ev["where"] == where


def test_half_and_full_arch_hold_the_same_rods():
    """The centred clamped arch on the half arch (handing over at the touch) and
    on the full arch from the start (solver.model = "full"): both rods touch at
    once, at the same dy, and the push's P at the waypoint is the same, to 100
    tol. So is it at tol 1e-6 and 1e-10 (closed-form shots: the points do not
    drift with tol)."""
    base = dict(CLAMPED, load={"path": [0.0, 0.44]})
    half = run(base)
    full = run(dict(base, solver={"tol": TOL, "model": "full"}))
    for r in (half, full):
        touch = [e for e in r.events if e["kind"] == "substrate_contact"]
        assert len(touch) == 1 and touch[0]["end"] == "both", r.events
    assert full.events[0]["dy"] == pytest.approx(half.events[0]["dy"], abs=10 * TOL)
    assert all(row["model"] == "full" for row in full.points.rows)
    P = half.points.rows[-1]["P"]
    assert full.points.rows[-1]["P"] == pytest.approx(P, abs=100 * TOL)
    for tol in (1e-6, 1e-10):
        other = run(dict(base, solver={"tol": tol}))
        assert other.points.rows[-1]["P"] == pytest.approx(P, abs=100 * max(tol, TOL))


def test_a_snaps_search_holds_a_friction_ends_arm_and_lands():
    """Deep-hinged sweep seed 4: 131.1 deg, hinge and friction end (mu = 0.3). The
    snap's search reaches the friction end's rod on the substrate and holds it
    (one substrate_contact, met during the snap, followed), the contact slipping
    outward at once; the snap lands there. (It used to stop the search; before
    that, the contact was recorded twice.) On the way back from the turning
    waypoint the contact re-sticks and slips again, and where its push returns to
    zero the released rod would cross the substrate: the run stops (status 2)
    and says so."""
    r = run({"arch": {"phi_deg": 131.0659619984952},
             "ends": {"left": {"support": "pinned"},
                      "right": {"support": "friction", "mu": 0.3}},
             "load": {"path": [0.0, 0.66500513193379, 0.10349032570736018]},
             "solver": {"tol": 1e-6}})
    touches = [e for e in r.events if e["kind"] == "substrate_contact"]
    assert touches[0]["during"] == "snap" and touches[0]["followed"]
    assert touches[0]["where"]["s"] > 0        # the friction end's (right) arm
    assert len([e for e in touches if e.get("during") == "snap"]) == 1
    kinds = [e["kind"] for e in r.events]
    assert kinds.index("substrate_contact") < kinds.index("snap")
    slip = r.events[kinds.index("substrate_slip")]
    assert slip["during"] == "snap" and slip["direction"] == "slip_out"
    assert r.status == 2 and "released the rod would cross the substrate" in r.message
    assert "substrate_stick" in kinds[kinds.index("snap"):]
    assert not r.events[-1]["followed"]
    assert max(r.points["residual"]) <= 1e-6


@pytest.mark.parametrize("kind, said", [("rod_load", "rolls along the arm to the load point"),
                                        ("rod_end", "rolls along the arm to its end")])
def test_a_held_contact_at_the_end_of_its_rod_stops_and_says_where(kind, said):
    """No scene reaches these margins (the contact point sliding to the load point
    or to the end), so the driver is asked at a held state of the off-centre
    clamped arch: the run stops (status 2), naming the arm, the event the held
    contact's, not followed, with its push."""
    from elastica_bvp.protocol import Driver
    r = run(OFF_CENTRE)
    p, u, row = _held(r)[5]
    drv = Driver(p, [0.0, 0.3], TOL)
    assert drv._rod_transition(kind, "left", p, u, 1.0) == (p, u, None, True)
    assert drv.status == 2 and said in drv.message
    assert "The left arm's rod is held on the substrate" in drv.message
    ev = drv.events[-1]
    assert ev["kind"] == "substrate_contact" and not ev["followed"]
    assert ev["N_substrate"] == pytest.approx(row["N_substrate_left"])
    assert ev["where"]["s"] == pytest.approx(row["s_substrate_left"])


def test_a_touch_whose_push_would_fall_is_not_held():
    """At the touch of the off-centre clamped arch (the free state just before it),
    with the loading undone (d = -1) the held rod's push would fall from zero:
    no mode set holds it, and the driver stops there saying it would have to
    pull; with the loading (d = +1) it is held (followed, N = 0 at the touch)."""
    from elastica_bvp.protocol import Driver
    r = run(OFF_CENTRE)
    i = next(k for k, (p, _) in enumerate(r._states) if isinstance(p, FullArchRodOnSubstrate))
    free, u = r._states[i - 1]
    for d, held in ((1.0, True), (-1.0, False)):
        drv = Driver(free, [0.0, 0.3], TOL)
        p, w, t, stopped = drv._hold_rod(free, u, d)
        assert stopped is (not held)
        if held:
            assert isinstance(p, FullArchRodOnSubstrate) and drv.events[-1]["followed"]
            assert abs(p.observe(w)["N_substrate_left"]) <= TOL * p.f
        else:
            assert drv.status == 2 and "would have to pull" in drv.message


def test_a_touch_beside_a_clamp_on_a_snaps_search_is_held_alike_at_every_tol():
    """178.8 deg, hinge left and clamp right, free indenter (the deep hinged
    sweep's seed 234): the snap from the fold at dy = 0.445 touches the
    substrate beside the clamp (s = 0.925). Entered as it is, that set's
    Jacobian is regular, if barely (its singular values 4.6e-5 apart). Judged
    singular against 100 tol, it was at tol 1e-6 and not at 1e-7: the run at 1e-6
    stopped at the touch (2), the others held it and went on to the waypoint.
    Now at both tols the touch is held and the snap lands at the same point."""
    scene = {"arch": {"phi_deg": 178.76804384369842},
             "ends": {"left": {"support": "pinned"}, "right": {"support": "clamped"}},
             "load": {"path": [0.0, 0.538542050330794], "indenter": "free"}}
    got = {}
    for tol in (1e-6, 1e-9):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 0, r.message
        touch = [e for e in r.events if e["kind"] == "substrate_contact"][0]
        assert touch["followed"] and touch["during"] == "snap" and touch["end"] == "right"
        snap = [e for e in r.events if e["kind"] == "snap"][0]
        got[tol] = (touch["dy"], snap["dy"], snap["P"])
    loose = 100 * 1e-6
    assert got[1e-6][0] == pytest.approx(got[1e-9][0], abs=loose)
    assert got[1e-6][1] == pytest.approx(got[1e-9][1], abs=loose)
    assert got[1e-6][2] == pytest.approx(got[1e-9][2], rel=loose)


def test_a_held_contact_that_reaches_the_load_point_stops_there_at_every_tol():
    """41.0 deg hinged, free indenter, force control (the variant draws' seed 225):
    after its sway's snap the left rod is held on the substrate, and its contact
    point rolls along the arm to the load point, where the model ends. There the
    stretch between them shrinks to nothing, and dy's rate and the Jacobian's
    determinant go to zero with it. At tol 1e-6 the run reported a limit point and
    a branch point 2.6e-9 in arclength short of the stop and searched on from
    them; at 1e-9 it stopped. A path event within tol of that stop is now the
    stop: both tols give the same events, and the stop at the same dy and P (the
    1e-9 one located to a bracket, which holds the 1e-6 one's P)."""
    scene = {"arch": {"phi_deg": 40.97756852072832}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 54.94643019682051], "indenter": "free",
                      "control": "force"}}
    got = {}
    for tol in (1e-6, 1e-9):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 2, r.message
        assert "the contact point rolls along the arm to the load point" in r.message
        got[tol] = r
    kinds = {tol: [(e["kind"], e.get("end")) for e in r.events] for tol, r in got.items()}
    assert kinds[1e-6] == kinds[1e-9]
    stop6, stop9 = got[1e-6].events[-1], got[1e-9].events[-1]
    assert not stop6["followed"] and not stop9["followed"]
    assert stop6["dy"] == pytest.approx(stop9["dy"], abs=100 * 1e-6)
    lo, hi = stop9.get("located_within", {}).get("P", (stop9["P"], stop9["P"]))
    assert lo - 100 * 1e-6 * hi <= stop6["P"] <= hi + 100 * 1e-6 * hi
