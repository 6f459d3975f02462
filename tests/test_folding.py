"""The deep arch that folds (issue 4): rolling contact and touching ends.

The checks are independent of the shooting that found the points:

* virtual work: along the path, dE/dsigma = P d(dy)/dsigma + 2 f_x d(anchor)/dsigma,
  with E the bending energy integrated from the shapes; the tips' push does no
  work (the tips stay on the axis) and rolling without slip none either;
* every point's residual re-checked by DOP853 (``residual``);
* the contact geometry at the events;
* reversibility of a stuck (dissipation-free) rolling push and release.
"""
import copy
import csv
import math

import numpy as np
import pytest

from elastica_bvp import run
from elastica_bvp.elastica.ends_touching import HalfArchEndsTouching
from elastica_bvp.elastica.tip_on_arm import FullArchTipOnArm
from elastica_bvp.elastica.tip_on_tail import FullArchTipOnTail
from elastica_bvp.result import write_csv
from elastica_bvp.numerics.continuation import newton, tangent

TOL = 1e-8


def _scene(mu, path):
    return {"arch": {"phi_deg": 170}, "ends": {"support": "friction", "mu": mu},
            "load": {"path": path}, "solver": {"tol": TOL, "follow": "symmetric"}}


@pytest.fixture(scope="module")
def folding():
    return run(_scene(0.2, [0.0, 0.3]))


def _virtual_work_gap(prob, u, eps=1e-4):
    """|dE/dsigma - work rate| along the tangent, relative; the central difference
    is O(eps^2) ~ 1e-8. The held indenter does not move horizontally: no work."""
    t = tangent(prob, u, np.eye(len(u))[-1] / prob.scale) * prob.scale
    dE = (prob.energy(u + eps * t) - prob.energy(u - eps * t)) / (2 * eps)
    o = prob.observe(u)
    work = o["P"] * (prob.gradient(u, "dy") @ t)
    for end, weight in ((("right", 2.0),) if prob.symmetric else (("right", 1.0), ("left", 1.0))):
        work += weight * o[f"fx_{end}"] * (prob.gradient(u, f"dx_{end}") @ t)
    return abs(dE - work) / (1 + abs(work))


def test_folds_rolls_and_the_ends_meet(folding):
    r = folding
    kinds = [e["kind"] for e in r.events]
    assert kinds[:4] == ["stick_to_slip", "branch_point", "rolling_contact", "self_contact"]
    assert r.status == 0, r.message
    # where the push returns to zero the tips meet at an angle: a contact could
    # slide smoothly onto the tails only with a vertical tangent at the tips, so
    # one tip slides past the other, onto its tail (test_the_touching_tips_...)
    p, u = [(p, u) for p, u in r._states if isinstance(p, HalfArchEndsTouching)][-1]
    assert math.pi < u[3] < 1.25 * math.pi
    assert abs(u[4]) <= TOL * p.fh                  # the push back at zero
    assert kinds[4] == "self_contact" and r.events[4]["ends"] == "tip on tail"
    roll = r.events[2]
    meet = r.events[3]
    assert meet["followed"] and meet["dy"] > roll["dy"]
    assert max(r.points["residual"]) <= TOL
    for (prob, u), row in zip(r._states, r.points.rows):
        if row["dy"] < roll["dy"] - 1e-12:
            assert "s_contact" not in row
        if isinstance(prob, HalfArchEndsTouching):
            assert u[4] >= -TOL * prob.fh                        # the tips push, never pull
            assert abs(prob.observe(u)["x_tip"]) <= TOL * prob.a  # on the axis
    # the last tip-mode point before rolling has its end angle at pi (to tol)
    tip_rows = [(p, u) for (p, u), row in zip(r._states, r.points.rows)
                if not getattr(p, "rolling", False)]
    p, u = tip_rows[-1]
    assert abs(p.observe(u)["theta_end_right"] - math.pi) <= 1e3 * TOL


def test_force_rises_steeply_once_the_ends_meet(folding):
    r = folding
    dy, P = r.points["dy"], r.points["P"]
    meet = [e for e in r.events if e["kind"] == "self_contact"][0]["dy"]
    roll = [e for e in r.events if e["kind"] == "rolling_contact"][0]["dy"]
    before = np.polyfit(dy[(dy >= roll) & (dy <= meet)], P[(dy >= roll) & (dy <= meet)], 1)[0]
    after = (P[-1] - np.interp(meet, dy, P)) / (dy[-1] - meet)
    assert after > 1.5 * before
    assert P[-1] > 5 * np.interp(meet, dy, P)


def test_virtual_work_in_every_regime(folding):
    """Tip, rolling (slipping inward), touching and held (a tip on a tail) points all
    balance energy and work; the held tip's push, frictionless and normal to the
    tail, does none."""
    seen = set()
    for (prob, u), row in zip(folding._states, folding.points.rows):
        if row["dy"] < 0.01:
            continue
        regime = ("touching" if isinstance(prob, HalfArchEndsTouching) else
                  "held" if isinstance(prob, FullArchTipOnTail) else
                  "rolling" if prob.rolling else "tip")
        seen.add(regime)
        assert _virtual_work_gap(prob, u) <= 1e-6, (regime, row["dy"])
    assert seen == {"tip", "rolling", "touching", "held"}


def test_stuck_rolling_is_reversible():
    """mu = 0.6: the ends stay stuck while they roll; push and release retrace the
    same curve (no dissipation), and the contact unrolls where it rolled."""
    marks = [0.03, 0.06, 0.08, 0.09]
    r = run(_scene(0.6, [0.0, *marks, 0.1, *marks[::-1], 0.0]))
    assert r.status == 0
    kinds = [e["kind"] for e in r.events]
    assert kinds == ["rolling_contact", "unroll"]
    on, off = r.events
    assert off["dy"] == pytest.approx(on["dy"], abs=10 * TOL)
    assert off["P"] == pytest.approx(on["P"], rel=10 * TOL)
    dy, P = r.points["dy"], r.points["P"]
    k = int(np.argmax(dy))
    for m in marks:      # the waypoints are points of both legs, to tol in dy
        i_up = int(np.argmin(np.abs(dy[:k] - m)))
        i_dn = k + int(np.argmin(np.abs(dy[k:] - m)))
        assert P[i_dn] == pytest.approx(P[i_up], rel=100 * TOL), m
    # the anchor stays put while the contact rolls
    assert np.allclose(r.points["dx"], 0.0, atol=TOL)
    rolled = [row["s_contact"] for row in r.points.rows if "s_contact" in row]
    assert min(rolled) < 0.99


def test_full_arch_rolls_as_the_half_arch():
    """The same symmetric scene on the full arch (two segments, each end rolling on
    its own) and on the half arch: the rolling branch agrees to tol."""
    a = run(_scene(0.2, [0.0, 0.055]))
    b = run({**_scene(0.2, [0.0, 0.055]), "solver": {"tol": TOL, "follow": "symmetric",
                                                       "model": "full"}})
    assert a.status == b.status == 0
    assert [e["kind"] for e in b.events].count("rolling_contact") == 2
    roll_a = [e for e in a.events if e["kind"] == "rolling_contact"][0]
    for e in b.events:
        if e["kind"] == "rolling_contact":
            assert e["dy"] == pytest.approx(roll_a["dy"], abs=10 * TOL)
    assert b.points["P"][-1] == pytest.approx(a.points["P"][-1], rel=10 * TOL)
    assert b.points["dx_left"][-1] == pytest.approx(a.points["dx"][-1], abs=10 * TOL)
    assert b.points.rows[-1]["s_contact_right"] == pytest.approx(a.points.rows[-1]["s_contact"],
                                                                 abs=10 * TOL)


@pytest.fixture(scope="module")
def sidesway():
    return run({"arch": {"phi_deg": 170}, "ends": {"support": "friction", "mu": 0.2},
                "load": {"path": [0.0, 0.3]}, "solver": {"tol": TOL}})


def test_sidesway_branch_rolls_one_end(sidesway):
    """By default the 170 deg arch sways at its branch point; on the asymmetric
    branch one end rolls first. The full arch's rolling points pass virtual work."""
    r = sidesway
    kinds = [e["kind"] for e in r.events]
    assert "branch_point" in kinds and "rolling_contact" in kinds
    assert r.events[-1]["kind"] == "self_contact" and r.status == 2
    assert max(r.points["residual"]) <= TOL
    rolled = [(p, u) for (p, u), row in zip(r._states, r.points.rows)
              if not p.symmetric and p.rolling]
    assert len(rolled) >= 3
    for p, u in rolled:
        assert _virtual_work_gap(p, u) <= 1e-6


def test_folded_arch_releases_through_the_axis_back_to_rest():
    """Push past the ends' meeting, then release: the tips stay pressed together
    while the contact rolls back to them; the tips then sit on the axis (stuck
    there: the mirror blocks inward slip) until they slip outward; the loop
    closes at rest, and every regime balances virtual work."""
    r = run(_scene(0.2, [0.0, 0.15, 0.0]))
    assert r.status == 0
    kinds = [e["kind"] for e in r.events]
    i = kinds.index("unroll")
    assert kinds.index("self_contact") < kinds.index("slip_to_stick") < i
    assert r.events[i]["at_axis"] and kinds[i + 1] == "stick_to_slip"
    assert r.events[i + 1]["direction"] == "slip_out"
    assert max(r.points["residual"]) <= TOL
    last = r.points.rows[-1]
    assert last["dy"] == pytest.approx(0.0, abs=TOL) and abs(last["P"]) <= TOL
    assert abs(last["dx"]) <= 10 * TOL                    # the stress-free arch again
    at_axis = [(p, u) for p, u in r._states if getattr(p, "at_axis", False)]
    assert at_axis
    for p, u in r._states[1:]:
        if p.observe(u)["dy"] > 0.01:
            assert _virtual_work_gap(p, u) <= 1e-6
    for p, u in at_axis:                                  # pinned on the axis
        assert p.tip_x(u) == pytest.approx(0.0, abs=TOL * p.a)


def test_a_frictionless_tip_on_the_axis_leaves_it_where_its_push_returns_to_zero():
    """150 deg, frictionless ends, free indenter, pushed to 0.35 and released: the
    ends roll and their tails touch on the axis at dy = 0.1018; released, the
    contact rolls back to the tips where it rolled, with the push back at zero.
    The tips then sit on the axis, held there by the mirror alone (no friction),
    so they leave it at once (``ends_separate`` with ``at_axis``). They used to
    stay stuck there with the mirror pulling on them (f_x down to -1.04: a
    tensile contact), and the run ended at a lift-off at dy = 0.043. Checked
    apart from the rule: a conservative arch retraces its push (P on the way
    back = a push's to the same dy, to 100 tol) and comes back unloaded; no row
    on the axis pulls.
    On the symmetric branch (``follow = "symmetric"``): frictionless ends under a
    free indenter hold nothing sideways, and the arch sways first (at dy = 0.0166);
    until session 42 the half arch did not see it (its antisymmetric
    determinant was zero at every state, the rigid slide)."""
    sc = {"arch": {"phi_deg": 150.0}, "ends": {"support": "frictionless"},
          "load": {"path": [0.0, 0.35, 0.0], "indenter": "free"},
          "solver": {"tol": TOL, "follow": "symmetric"}}
    r = run(sc)
    assert r.status == 0, r.message
    assert all(e["followed"] == "symmetric" for e in r.events if e["kind"] == "branch_point")
    r.events = [e for e in r.events if e["kind"] != "branch_point"]
    kinds = [e["kind"] for e in r.events]
    i = kinds.index("unroll")
    assert r.events[i]["at_axis"] and kinds[i + 1] == "ends_separate"
    assert r.events[i + 1]["at_axis"] and r.events[i + 1]["dy"] == pytest.approx(
        r.events[i]["dy"], abs=10 * TOL)           # located to tol
    for (p, u), row in zip(r._states, r.points.rows):
        if getattr(p, "at_axis", False):
            assert row["fx"] >= -TOL * p.f                # the mirror pushes, never pulls
    dys = [row["dy"] for row in r.points.rows]
    back = [row for row in r.points.rows[int(np.argmax(dys)) + 1:] if 0.01 < row["dy"] < 0.1]
    assert back and all(row["state"] == "sliding_free" for row in back)
    for row in (back[0], back[len(back) // 2], back[-1]):
        pushed = run(dict(sc, load=dict(sc["load"], path=[0.0, row["dy"]]))).points.rows[-1]
        assert pushed["P"] == pytest.approx(row["P"], abs=100 * TOL)
    last = r.points.rows[-1]
    assert last["dy"] == pytest.approx(0.0, abs=TOL) and abs(last["P"]) <= 10 * TOL


def test_frictionless_tips_that_meet_on_the_axis_as_they_roll_touch_and_push():
    """160 deg, frictionless ends, free indenter, pushed to 0.35 and released. With
    no horizontal force, the tips slide in and reach the axis exactly as their
    tangents come down to the substrate (dy = 0.0749). The run used to stop there
    at a self contact (status 2); the ends now roll and touch at once, the push
    N grows, and on the release the contact rolls back to the tips and they
    leave the axis where they met (one point, to 10 tol, the two events in
    either order). Checked apart from the rules: at the last
    standing row the tip is on the axis (to tol: 1e-12 where one step sees both
    events, 3.7e-9 where round-off parts them) with its tangent horizontal
    (1e-6); every touching row balances virtual work (1e-6); the conservative
    arch retraces its push (P on the way back = a push's, to 100 tol) and comes
    back unloaded.
    On the symmetric branch (``follow = "symmetric"``): frictionless ends under a
    free indenter hold nothing sideways, and the arch sways first (at dy = 0.0097);
    until session 42 the half arch did not see it (its antisymmetric
    determinant was zero at every state, the rigid slide)."""
    sc = {"arch": {"phi_deg": 160.0}, "ends": {"support": "frictionless"},
          "load": {"path": [0.0, 0.35, 0.0], "indenter": "free"},
          "solver": {"tol": TOL, "follow": "symmetric"}}
    r = run(sc)
    assert r.status == 0, r.message
    assert all(e["followed"] == "symmetric" for e in r.events if e["kind"] == "branch_point")
    r.events = [e for e in r.events if e["kind"] != "branch_point"]
    kinds = [e["kind"] for e in r.events]
    # released, the contact rolls back to the tips where they leave the axis: two
    # events at one point, in an order that is round-off's (the BLAS kernels')
    assert kinds[:2] == ["rolling_contact", "self_contact"]
    assert sorted(kinds[2:]) == ["ends_separate", "unroll"]
    assert r.events[2]["dy"] == pytest.approx(r.events[3]["dy"], abs=10 * TOL)
    roll, touch = r.events[0], r.events[1]
    # one point, each event located to tol (at one step where both are seen in it)
    assert touch["ends"] == "touch" and touch["followed"]
    assert touch["dy"] == pytest.approx(roll["dy"], abs=10 * TOL)
    i = next(i for i, (p, _) in enumerate(r._states) if isinstance(p, HalfArchEndsTouching))
    p, u = r._states[i - 1]
    assert abs(p.tip_x(u)) <= 10 * TOL          # the touch, located to tol
    assert p.observe(u)["theta_end_right"] == pytest.approx(math.pi, abs=1e-6)
    touching = [(p, u) for p, u in r._states if isinstance(p, HalfArchEndsTouching)]
    N = [float(u[4]) for _, u in touching]
    assert min(N) >= -TOL * touching[0][0].fh and max(N) > 1.0
    for p, u in touching[1::4]:
        assert _virtual_work_gap(p, u) <= 1e-6
    dys = [row["dy"] for row in r.points.rows]
    back = r.points.rows[int(np.argmax(dys)) + 1:]
    held = [row for row in back if row.get("N_tips") is not None and row["dy"] > 0.1]
    free = [row for row in back if row.get("N_tips") is None and 0.01 < row["dy"] < 0.07]
    assert held and free
    for row in (held[0], held[-1], free[len(free) // 2]):
        pushed = run(dict(sc, load=dict(sc["load"], path=[0.0, row["dy"]]))).points.rows[-1]
        assert pushed["P"] == pytest.approx(row["P"], abs=100 * TOL)
    last = r.points.rows[-1]
    assert last["dy"] == pytest.approx(0.0, abs=TOL) and abs(last["P"]) <= 10 * TOL


def test_where_the_self_gap_closes_with_the_unroll_at_the_axis_the_unroll_is_taken():
    """140.6 deg, mu = 0.0063, pushed to 0.2234 and released: the tips meet on the
    axis (dy = 0.121), and released, the contact rolls back to them at 0.1198.
    There the loaded rod reaches the axis at the tips' own contact, so the self
    gap closes together with the unroll margin; where the gap's event was
    located first the run stopped at a contact (status 2). It is the unroll: the
    loop closes at rest, and every regime balances virtual work."""
    sc = {"arch": {"phi_deg": 140.62039}, "ends": {"support": "friction", "mu": 0.00628},
          "load": {"path": [0.0, 0.22341, 0.0]}, "solver": {"tol": TOL}}
    r = run(sc)
    assert r.status == 0, r.message
    kinds = [e["kind"] for e in r.events]
    i = kinds.index("unroll")
    assert kinds.index("self_contact") < i and r.events[i]["at_axis"]
    assert kinds.count("self_contact") == 1
    assert max(r.points["residual"]) <= TOL
    last = r.points.rows[-1]
    assert last["dy"] == pytest.approx(0.0, abs=TOL) and abs(last["P"]) <= TOL
    assert abs(last["dx"]) <= 10 * TOL                    # the stress-free arch again
    for p, u in r._states[1:]:
        if p.observe(u)["dy"] > 0.01:
            assert _virtual_work_gap(p, u) <= 1e-6


def _dense_arms(prob, u, n=4001):
    """Both arms sampled densely by DOP853 (not the closed-form shots the run used)."""
    q = copy.copy(prob)
    q.shots, q._cache = "integrate", {}
    return {e: (s, np.column_stack([x, z])) for e, (s, _, x, z) in
            q._segments(u, n, 1e-12).items()}


def _distance_to_polyline(pt, s, poly, s_min):
    """Distance from pt to the polyline's part beyond arc length s_min, and the
    arc length of its foot."""
    keep = s >= s_min
    a, b, sa = poly[keep][:-1], poly[keep][1:], s[keep]
    ab = b - a
    t = np.clip(((pt - a) * ab).sum(1) / (ab * ab).sum(1), 0, 1)
    d = np.linalg.norm(pt - (a + t[:, None] * ab), axis=1)
    k = int(np.argmin(d))
    return float(d[k]), float(sa[k] + t[k] * (sa[k + 1] - sa[k]))


def test_sidesway_tails_pass_over_each_other_before_they_touch(sidesway):
    """On the 170 deg sidesway branch the left end rolls and slides inward; its
    tail passes over the right tip (their abscissae cross) without touching it.
    The arms meet later: the right tip, once that end rolls too, curls up under
    the left tail. Checked on dense DOP853 shapes, brute force."""
    r = sidesway
    ev = r.events[-1]
    assert ev["kind"] == "self_contact" and r.status == 2
    full = [(p, u, row) for (p, u), row in zip(r._states, r.points.rows) if not p.symmetric]
    gaps_x, heights = [], []
    for p, u, row in full:
        arms = _dense_arms(p, u, 801)
        gaps_x.append(arms["right"][1][-1, 0] - arms["left"][1][-1, 0])
        heights.append(arms["left"][1][-1, 1])
    k = next(i for i in range(1, len(gaps_x)) if gaps_x[i] < 0 <= gaps_x[i - 1])
    assert full[k][2]["dy"] < ev["dy"] - 0.03      # long before the contact
    # where the abscissae cross, the left tip is clear above the right one
    assert heights[k] > 1e-3
    p, u, _ = full[k]
    arms = _dense_arms(p, u)
    d_tip, _ = _distance_to_polyline(arms["left"][1][-1], *arms["right"], 0.5)
    assert d_tip > 1e-3
    # at the located contact the right tip is on the left arm, at the reported s
    p, u = r._states[-1]
    arms = _dense_arms(p, u)
    s_r, s_l = ev["where"]["s"][1], -ev["where"]["s"][0]
    assert s_r == pytest.approx(1.0, abs=1e-6)
    d, foot = _distance_to_polyline(arms["right"][1][-1], *arms["left"], 0.5)
    assert d <= 1e-6 and foot == pytest.approx(s_l, abs=1e-4)
    # and the step before it was clear of the arm
    p, u = r._states[-2]
    arms = _dense_arms(p, u)
    assert _distance_to_polyline(arms["right"][1][-1], *arms["left"], 0.5)[0] > 2 * d


def test_full_arch_finds_the_tips_meeting_where_the_half_arch_does(folding):
    """Two different gaps: the half arch's distance from the axis (its mirror)
    and the full arch's distance between its arms (self_gap.py). On the
    symmetric scene the tips meet at the same dy, to tol."""
    b = run({**_scene(0.2, [0.0, 0.08]), "solver": {"tol": TOL, "follow": "symmetric",
                                                      "model": "full"}})
    meet_a = [e for e in folding.events if e["kind"] == "self_contact"][0]
    ev = b.events[-1]
    assert ev["kind"] == "self_contact" and b.status == 2
    assert ev["dy"] == pytest.approx(meet_a["dy"], abs=10 * TOL)
    assert ev["where"]["s"] == pytest.approx([-1.0, 1.0], abs=1e-6)
    assert abs(ev["where"]["x"]) < 1e-9


def _touching_onset(r):
    """The tip-on-tail model at the run's last (located) self contact, N = 0."""
    p, u = r._states[-1]
    where = r.events[-1]["where"]
    t = tangent(p, u, np.eye(len(u))[-1] / p.scale)
    return p, u, FullArchTipOnTail.start(p, u, where, u - 1e-4 * t * p.scale)


def test_the_sidesway_tip_on_tail_admits_no_quasi_static_path(sidesway):
    """Where the right tip meets the left tail, the run stops and says no
    quasi-static path goes on. Checked here from the models' own tangents:
    for every mode pair friction allows (the left end at its inward limit may
    slip on or stick; the right one, inside its cone, sticks), the contact held
    needs a pull (N falls as dy grows). Released, the tip moves into the tail
    (the arms' gap falls) if the left end slips on, and the left end leaves its
    cone if it sticks."""
    r = sidesway
    assert r.events[-1]["followed"] is False and "no quasi-static path" in r.message
    assert any("tip meeting the other end's rolled tail" in e for e in r.effects["included"])
    p, u, (touch, v) = _touching_onset(r)
    assert touch.toucher == "right"
    obs = p.observe(u)
    assert obs["fx_left"] == pytest.approx(-0.2 * obs["fy_left"], abs=1e-8) or \
        obs["fx_left"] == pytest.approx(0.2 * obs["fy_left"], abs=1e-8)
    assert abs(obs["fx_right"]) < 0.2 * obs["fy_right"] - 1e-3      # inside its cone
    for left in ("slip_in", "stuck"):
        modes, anchors = {"left": left, "right": "stuck"}, {"left": obs["dx_left"]}
        for model, w in ((touch, v), (p, u)):
            q = model.with_modes(modes, anchors)
            t = tangent(q, w, np.eye(len(w))[-1] / q.scale) * q.scale
            t = t if t[-1] > 0 else -t                                # dy grows
            if model is touch:
                assert t[8] < 0                                       # N would fall
            elif left == "slip_in":
                eps = 1e-6
                assert q.contact_gaps(w + eps * t)["self"] < q.contact_gaps(w - eps * t)["self"]
            else:       # released and stuck, the left end would leave its cone
                rates = {k: q.gradient(w, f"{k}_left") @ t for k in ("fx", "fy")}
                assert q.supports["left"].friction_margin(rates)["slip_in"] < 0


def test_a_tip_held_on_a_tail_balances_virtual_work(sidesway):
    """The model the onset is decided with: along its branch, where the push N > 0
    (dy decreasing from the touch), the bending energy's rate equals the work of
    P and the ends' friction forces; the frictionless push, normal to the tail
    at a point sliding along it, does none. The tip stays on the tail, on dense
    DOP853 shapes."""
    p, u, (touch, v) = _touching_onset(sidesway)
    t = tangent(touch, v, -np.eye(len(v))[-1] / touch.scale)
    checked = 0
    for _ in range(4):
        out = newton(touch, v + 0.05 * t * touch.scale, t, TOL)
        assert out is not None
        v = out[0]
        t = tangent(touch, v, t)
        if touch.observe(v)["N_contact"] > 1e-3:
            assert _virtual_work_gap(touch, v) <= 1e-6
            arms = _dense_arms(touch, v)
            d, _ = _distance_to_polyline(arms["right"][1][-1], *arms["left"], 0.5)
            assert d <= 1e-6
            checked += 1
    assert checked >= 3


def _held(r):
    """The rows of r with a tip held on a tail: (model, unknowns, row)."""
    return [(p, u, row) for (p, u), row in zip(r._states, r.points.rows)
            if isinstance(p, FullArchTipOnTail)]


def test_the_touching_tips_slide_one_onto_the_others_tail_and_hold(folding, tmp_path):
    """Where the touching tips' push returns to zero (dy = 0.215) their free tails
    would overlap, so one tip slides past the other. The run takes the right tip
    onto the left tail, held there by a frictionless push N along the tail's
    normal (FullArchTipOnTail), and follows the hold to the waypoint; the force
    keeps rising. Checked apart from the equations the run solved: on dense
    DOP853 shapes the right tip lies on the left tail and the arms are clear of
    each other and of the substrate everywhere else; every row obeys friction,
    read from the rows alone; P is continuous at the hand-over. (The held rows
    balance virtual work: test_virtual_work_in_every_regime.)"""
    from test_hard_cases import rows_breaking_friction
    r = folding
    onto = r.events[4]
    assert onto["from"] == "touching tips" and onto["followed"] and onto["end"] == "right"
    touching = [(p, u, row) for (p, u), row in zip(r._states, r.points.rows)
                if isinstance(p, HalfArchEndsTouching)]
    held = _held(r)
    assert len(held) >= 10 and held[-1][2]["dy"] == pytest.approx(0.3, abs=TOL)
    assert onto["dy"] == pytest.approx(touching[-1][2]["dy"], abs=10 * TOL)
    # the event is the held model's own state at the hand-over
    assert onto["P"] == pytest.approx(touching[-1][2]["P"], rel=100 * TOL)
    N = np.array([row["N_contact"] for _, _, row in held])
    assert np.all(N >= -TOL * held[0][0].fh) and np.all(np.diff(N) > 0)
    assert held[-1][2]["P"] > 1.5 * onto["P"]
    for p, u, row in (held[1], held[len(held) // 2], held[-1]):
        arms = _dense_arms(p, u)
        tip = arms["right"][1][-1]
        d, _ = _distance_to_polyline(tip, *arms["left"], 0.5)
        assert d <= 1e-6, row["dy"]
        # away from the held tip (the last 0.05 of the right arm) the arms are apart
        s_r, pts_r = arms["right"]
        near = pts_r[s_r < s_r[-1] - 0.05]
        s_l, pts_l = arms["left"]
        far = (s_l[:, None] + s_r[s_r < s_r[-1] - 0.05][None, :]) > 0.5
        gaps = np.linalg.norm(pts_l[:, None, :] - near[None, :, :], axis=2)
        assert gaps[far].min() > 1e-3, row["dy"]
        assert min(pts_l[:, 1].min(), pts_r[:, 1].min()) >= -1e-9
    assert rows_breaking_friction(r.points.rows, 0.2, TOL, r._states[0][0].f) == []
    # points.csv carries the push, blank on the rows without a hold
    write_csv(r.points, tmp_path / "points.csv")
    with open(tmp_path / "points.csv") as f:
        table = list(csv.DictReader(f))
    assert [float(row["N_contact"]) for row in table if row["N_contact"]] == \
        pytest.approx(list(N), rel=1e-12)


def test_the_hold_of_the_left_tip_is_the_mirror_image():
    """The held model with the left tip on the right tail, started where the
    run's right tip slid onto the left tail, mirrored: at the same dy its
    force and its ends' displacements are the run's, each end's for the other
    (to tol), an independent check of the model's two orientations."""
    r = run(_scene(0.2, [0.0, 0.23]))
    held = _held(r)
    p, u, _ = held[0]
    full, w = p.released(u)
    # the state at the hand-over (N = 0) with the left tip on the very tip of the
    # right tail: the same, mirror-symmetric arch
    sides = [FullArchTipOnTail.at_tips(full, w, "left", s) for s in (1.0, -1.0)]
    mirror, v = next((m, x) for m, x in sides if m.contact_margins(x)["angle"] > 0)
    obs = p.observe(u)
    mirror = mirror.with_modes({"left": p.modes["right"], "right": p.modes["left"]},
                               {"left": obs["dx_right"]})
    e = np.eye(len(v))[-1]
    t = tangent(mirror, v, e / mirror.scale)
    t = t if t[-1] > 0 else -t
    for _ in range(40):          # small steps along the mirror hold, to dy ~ 0.225
        out = newton(mirror, v + 0.02 * t * mirror.scale, t, TOL)
        assert out is not None
        v, t = out[0], tangent(mirror, out[0], t)
        if mirror.observe(v)["dy"] >= 0.225:
            break
    m = mirror.observe(v)
    assert 0.225 <= m["dy"] < 0.23 and m["N_contact"] > 0
    # the run's hold at that dy: Newton at fixed dy from its nearest row
    q, x, _ = min(held, key=lambda h: abs(h[2]["dy"] - m["dy"]))
    x = x.copy()
    x[-1] = m["dy"]
    out = newton(q, x, e, TOL)
    assert out is not None
    o = q.observe(out[0])
    assert o["P"] == pytest.approx(m["P"], rel=100 * TOL)
    assert o["N_contact"] == pytest.approx(m["N_contact"], rel=1e-6)
    for a, b in (("left", "right"), ("right", "left")):
        assert o[f"dx_{a}"] == pytest.approx(m[f"dx_{b}"], abs=100 * TOL)


def test_released_from_the_hold_no_mode_pair_unloads_quasi_statically(folding):
    """Pushed to 0.3 on the hold and released, the run stops at the reversal
    (status 2) and says a snap would be due. Checked from the held model's own
    tangents with dy falling, for each mode pair friction allows there (the left
    end, slipping inward, may stick; the right one, stuck inside its cone, may
    slip outward only where it reaches that edge): both stuck, the left end
    leaves its cone; the left slipping inward, it moves outward instead."""
    p, u, row = _held(folding)[-1]
    assert row["state_left"] == "slip_in" and row["state_right"] == "stuck"
    obs = p.observe(u)
    mu = 0.2
    assert abs(obs["fx_right"]) < mu * obs["fy_right"] - 1e-2        # inside its cone
    for left in ("stuck", "slip_in"):
        q = p.with_modes({"left": left}, {"left": obs["dx_left"]})
        t = tangent(q, u, -np.eye(len(u))[-1] / q.scale) * q.scale
        t = t if t[-1] < 0 else -t                                    # dy falls
        rate = {k: float(q.gradient(u, k) @ t) for k in ("fx_left", "fy_left", "dx_left")}
        if left == "stuck":
            assert mu * rate["fy_left"] - rate["fx_left"] < 0       # out of its cone inward
        else:
            assert rate["dx_left"] > 0                              # moves outward
    r = run(_scene(0.2, [0.0, 0.3, 0.0]))
    assert r.status == 2 and "snap would be due" in r.message
    assert r.events[-1]["ends"] == "tip on tail" and not r.events[-1]["followed"]
    assert r.points.rows[-1]["dy"] == pytest.approx(0.3, abs=TOL)


def _signed_side(pt, s, poly, s_min=0.5):
    """The signed distance of pt from the polyline's part beyond s_min, positive on
    its left (the normal turned counter-clockwise from its direction of growing s)."""
    d, foot = _distance_to_polyline(pt, s, poly, s_min)
    k = int(np.clip(np.searchsorted(s, foot), 1, len(s) - 1))
    t = poly[k] - poly[k - 1]
    n = np.array([-t[1], t[0]]) / np.linalg.norm(t)
    return d * np.sign((pt - poly[k - 1]) @ n)


def test_a_hold_whose_push_returns_to_zero_where_the_tip_would_cross_stops():
    """139.99 deg, mu = 0.00267, a near-boundary push: the ends slip inward and
    roll, the tips touch (dy = 0.121), and where their push returns to zero
    (0.4225) with the tails overlapping the right tip is held on the left tail.
    The right end slips outward, and at 0.4263 the push is back at zero. Released
    there, the tip would cross the tail, so the run stops (status 2) and says
    so. Checked on dense DOP853 shapes: the free arch one small Newton step on
    along its tangent (dy growing, the ends in their modes) has the right tip
    on the other side of the left tail from the right rod behind it; the held
    rows balance virtual work."""
    r = run({"arch": {"phi_deg": 139.99}, "ends": {"support": "friction", "mu": 0.00267},
             "load": {"path": [0.0, 0.43]}, "solver": {"tol": TOL}})
    assert r.status == 2 and "released the tip would cross the left end's tail" in r.message
    stop = r.events[-1]
    assert stop["ends"] == "tip on tail" and not stop["followed"]
    assert 0.42 < stop["dy"] < 0.43 and abs(stop["N_contact"]) <= TOL * r._states[0][0].fh
    held = _held(r)
    assert len(held) >= 3
    for p, u, _ in held:
        assert _virtual_work_gap(p, u) <= 1e-6
    p, u = r._states[-1]
    arms = _dense_arms(p, u)
    s_r, pts_r = arms["right"]
    behind = pts_r[np.searchsorted(s_r, s_r[-1] - 0.02)]
    side = np.sign(_signed_side(behind, *arms["left"]))
    free, v = p.released(u)
    t = tangent(free, v, np.eye(len(v))[-1] / free.scale)
    t = t if t[-1] > 0 else -t
    out = newton(free, v + 1e-3 * t * free.scale, t, TOL)
    assert out is not None and free.observe(out[0])["dy"] > stop["dy"]
    arms = _dense_arms(free, out[0])
    assert side * _signed_side(arms["right"][1][-1], *arms["left"]) < -1e-6


@pytest.mark.parametrize("phi_deg, mu, path", [
    (160.30387, 0.17881, [0.0, 0.15308]),          # on the push
    (173.41084, 0.28939, [0.0, 0.17825, 0.0]),     # on the release
])
def test_a_rolled_tip_that_lands_on_the_other_arm_is_held_there(phi_deg, mu, path):
    """Deep arches on their sidesway branch, from a sweep of folding scenes: the
    left end has rolled, and its tip comes down on the right arm's loaded rod,
    beside the right end, at a small angle (1-2 deg). The touch is held
    (FullArchTipOnArm: a frictionless push N along the arm's normal) and
    followed until a snap is due, where the run stops and says so. Checked
    apart from the equations the run solved: released at the touch, the free
    arch (Newton at the first held row's dy) has the left tip across the right
    arm, on dense DOP853 shapes, so the touch cannot release; every held row
    has the left tip on the right arm at the contact's arc length (dense
    shapes, 1e-9), N > 0, rising from the touch, and balances virtual work; and
    every row obeys friction, read from the rows alone."""
    from test_hard_cases import rows_breaking_friction
    r = run({"arch": {"phi_deg": phi_deg}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": path}, "solver": {"tol": TOL}})
    touch = [e for e in r.events if e.get("ends") == "tip on arm"]
    assert touch[0]["followed"] and touch[0]["end"] == "left"
    assert r.status == 2 and "held on the right arm" in r.message
    assert "snap would be due" in r.message and not touch[-1]["followed"]
    i0 = next(i for i, (p, _) in enumerate(r._states) if isinstance(p, FullArchTipOnArm))
    held = [(p, u) for p, u in r._states[i0:] if isinstance(p, FullArchTipOnArm)]
    assert len(held) >= 2
    # released at the touch, the tip would cross the arm
    free, v = r._states[i0 - 1]
    arms = _dense_arms(free, v)
    s_l, pts_l = arms["left"]
    side = np.sign(_signed_side(pts_l[np.searchsorted(s_l, s_l[-1] - 0.02)], *arms["right"]))
    x = v.copy()
    x[-1] = held[0][0].observe(held[0][1])["dy"]
    out = newton(free, x, np.eye(len(x))[-1], TOL)
    assert out is not None
    arms = _dense_arms(free, out[0])
    assert side * _signed_side(arms["left"][1][-1], *arms["right"]) < -1e-6
    N = [p.observe(u)["N_contact"] for p, u in held]
    assert min(N) > 0 and N[1] > N[0]
    for p, u in held:
        assert _virtual_work_gap(p, u) <= 1e-6
        arms = _dense_arms(p, u)
        d, foot = _distance_to_polyline(arms["left"][1][-1], *arms["right"], 0.5)
        assert d <= 1e-9 and foot == pytest.approx(u[9], abs=1e-6)
    assert rows_breaking_friction(r.points.rows, mu, TOL, r._states[0][0].f) == []


def test_a_grazing_touch_is_located_on_the_curves_not_their_chords():
    """174.4 deg, mu = 0.050 on its sidesway branch: the left end rolls and slides
    inward, and its tail, just above the substrate, comes to the right tip along
    the substrate, at a grazing angle. The self gap's sampled polylines cross
    there a chord's sagitta (~3e-5 at 121 samples per L) before the curves do,
    and the run used to stop at dy = 0.0434 with the right tip still standing
    and 2e-5 from the tail. The crossing is now confirmed on the curves: the
    right end rolls first (dy = 0.0485), and the right tip meets the left tail
    at dy = 0.0487. Checked on dense DOP853 shapes: the right tip is on the left
    tail to 1e-6, beyond the left end's rolling contact, and farther from it on
    the row before."""
    r = run({"arch": {"phi_deg": 174.41484}, "ends": {"support": "friction", "mu": 0.05046},
             "load": {"path": [0.0, 0.19024]}, "solver": {"tol": TOL}})
    assert r.status == 2
    touch = r.events[-1]
    rolled = [e["end"] for e in r.events if e["kind"] == "rolling_contact"]
    assert touch["kind"] == "self_contact" and rolled == ["left", "right"]
    assert touch["where"]["s"][1] == pytest.approx(1.0, abs=1e-9)
    p, u = r._states[-1]
    arms = _dense_arms(p, u)
    d, foot = _distance_to_polyline(arms["right"][1][-1], *arms["left"], 0.5)
    assert d <= 1e-6 and foot > p.observe(u)["s_contact_left"]
    p, u = r._states[-2]
    arms = _dense_arms(p, u)
    assert _distance_to_polyline(arms["right"][1][-1], *arms["left"], 0.5)[0] > 2 * d


def test_a_grazing_tip_located_at_a_coarse_tol_is_still_a_tip():
    """173.6 deg off centre (e/R = 0.562, mu = 0.455) at tol 1e-6, from the
    off-centre sweep: the right tip comes down on the left arm at a grazing
    angle, and the contact is located a little past the touch, its foot 4e-6
    behind the tip. It was once taken for two points away from the tips. It is
    the tip to the location's accuracy (100 tol): the touch is held (tip on
    arm). Checked on dense DOP853 shapes at the located point: the right tip
    is within 1e-4 of the left arm, at the reported arc length."""
    r = run({"arch": {"phi_deg": 173.60786431168316},
             "ends": {"support": "friction", "mu": 0.45488541175944297},
             "load": {"path": [0.0, 0.3670529082580553], "offset": 0.5621945349222288},
             "solver": {"tol": 1e-6}})
    touch = next(e for e in r.events if e.get("ends") == "tip on arm")
    assert touch["followed"] and touch["end"] == "right"
    assert 1e-6 < 1.0 - touch["where"]["s"][1] < 1e-4
    i0 = next(i for i, (p, _) in enumerate(r._states) if isinstance(p, FullArchTipOnArm))
    free, v = r._states[i0 - 1]
    arms = _dense_arms(free, v)
    d, foot = _distance_to_polyline(arms["right"][1][-1], *arms["left"], 0.5)
    assert d <= 1e-4 and foot == pytest.approx(r.scene.s_e - touch["where"]["s"][0], abs=1e-3)
