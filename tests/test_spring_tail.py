"""A spring end whose tangent reaches the substrate rolls with its tip lifted and
pulled by the spring (elastica/spring_tail.py).

Checked against what the model does not solve for:

* virtual work: the bending energy's rate, from the shapes, equals the work of
  P and of the springs on the tips (the frictionless rolling contact does none);
* the geometry on dense DOP853 shapes: the arm touches the substrate at the
  contact, flat there, and clears it everywhere else; the tip is in the air, and
  the spring's force is -k times the tip's own displacement, read off the shape;
* a conservative loop (springs, no friction) retraces itself: the roll and the
  unroll at the same dy, the same P on the way back;
* the chain, which knows nothing of this geometry (slow);
* the Jacobian against central differences of the residual.
"""
import numpy as np
import pytest

from elastica_bvp import run
from elastica_bvp.elastica.spring_tail import FullArchSpringTail
from test_folding import _dense_arms, _virtual_work_gap
from test_held_jacobians import _jacobian_gap, _off

TOL = 1e-8
SYMMETRIC = {"arch": {"phi_deg": 160}, "ends": {"support": "spring", "k": 10.0},
             "solver": {"tol": TOL}}
# sways at dy = 0.060, and its left end rolls at 0.086
SWAYED = {"arch": {"phi_deg": 140}, "ends": {"support": "spring", "k": 3.0},
          "load": {"path": [0.0, 0.15]}, "solver": {"tol": TOL}}
# a hinge and a spring end off centre: the spring end rolls alone
MIXED = {"arch": {"phi_deg": 161.22681941690064},
         "ends": {"left": {"support": "pinned"}, "right": {"support": "spring", "k": 5.0}},
         "load": {"path": [0.0, 0.2]}, "solver": {"tol": TOL}}


def _tailed(r):
    return [(p, u, row) for (p, u), row in zip(r._states, r.points.rows)
            if isinstance(p, FullArchSpringTail)]


@pytest.fixture(scope="module")
def loop():
    return run(dict(SYMMETRIC, load={"path": [0.0, 0.14, 0.0]}))


@pytest.fixture(scope="module", params=["symmetric", "swayed", "mixed"])
def tailed(request, loop):
    r = loop if request.param == "symmetric" else run(
        {"swayed": SWAYED, "mixed": MIXED}[request.param])
    assert r.status == 0, r.message
    held = _tailed(r)
    assert len(held) >= 5
    return request.param, r, held


def test_the_symmetric_arch_rolls_both_spring_ends_on_the_full_arch(loop):
    r = loop
    kinds = [(e["kind"], e.get("end")) for e in r.events]
    # the two unrolls are at one point of the symmetric branch (in either order)
    assert kinds[0] == ("rolling_contact", "both")
    assert sorted(kinds[1:]) == [("unroll", "left"), ("unroll", "right")]
    assert r.events[1]["dy"] == pytest.approx(r.events[2]["dy"], abs=TOL)
    assert any("rolling spring ends" in s for s in r.effects["included"])
    assert "full_arch from the spring ends' roll (dy = 0.09" in r.model
    held = _tailed(r)
    p, u, _ = held[0]
    assert p.spring_tails == frozenset({"right", "left"})
    # P is continuous at the hand-over from the half arch (the onset: s_c = 1)
    i = next(i for i, (q, _) in enumerate(r._states) if isinstance(q, FullArchSpringTail))
    before, after = r.points.rows[i - 1], r.points.rows[i]
    slope = (after["P"] - before["P"]) / (after["dy"] - before["dy"])
    assert 0 < slope < 100


def test_every_rolled_row_balances_virtual_work(tailed):
    name, r, held = tailed
    for p, u, row in held:
        assert _virtual_work_gap(p, u) <= 1e-6, (name, row["dy"])


def test_the_tip_is_lifted_and_pulled_by_its_spring(tailed):
    """On dense DOP853 shapes: the arm meets the substrate at the contact s_c, flat
    (theta = pi there), and is above it everywhere else, the tip by a finite
    height; and the spring's force is -k times the tip's displacement from where
    it stood, both read off the shape."""
    name, r, held = tailed
    # rows with a tail of some length (at a roll's onset or its unroll the tip is
    # at the contact, on the substrate)
    held = [(p, u, row) for p, u, row in held
            if min(p.unroll_margin(u, e) for e in p.spring_tails) > 1e-6]
    for p, u, row in (held[0], held[len(held) // 2], held[-1]):
        obs = p.observe(u)
        arms = _dense_arms(p, u)
        for end in p.spring_tails:
            s, pts = arms[end]
            s_c = obs[f"s_contact_{end}"]
            i = int(np.argmin(np.abs(s - s_c)))
            assert abs(pts[i, 1]) <= 1e-9, (name, end)
            # flat at the contact: the chord across it is horizontal to O(ds^2)
            assert abs(pts[i + 1, 1] - pts[i - 1, 1]) <= 1e-6
            away = np.abs(s - s_c) > 0.02
            assert pts[away, 1].min() > 0, (name, end)
            assert pts[-1, 1] > 0                           # the tip in the air
            sign = 1.0 if end == "right" else -1.0
            dx_tip = sign * pts[-1, 0] - p.x0
            k = p.supports[end].k
            assert obs[f"fx_{end}"] == pytest.approx(-k * dx_tip, abs=1e-6 * max(1, k))


def test_the_conservative_loop_retraces_itself(loop):
    """Springs and a frictionless substrate store or pass on all the work: the
    release goes back through the same states. The roll and the unrolls at the
    same dy (to 1e-6, the events' location); at rows of the way back, rolled and
    not, the P of a push to the same dy, to 100 tol; back at dy = 0 the arch is
    unloaded."""
    r = loop
    dys = [row["dy"] for row in r.points.rows]
    back = r.points.rows[int(np.argmax(dys)) + 1:]
    rolled = [row for row in back if row.get("s_contact_right")]
    standing = [row for row in back if not row.get("s_contact_right") and row["dy"] > 0.01]
    assert rolled and standing
    for row in (rolled[0], rolled[-1], standing[0]):
        pushed = run(dict(SYMMETRIC, load={"path": [0.0, row["dy"]]})).points.rows[-1]
        assert pushed["P"] == pytest.approx(row["P"], abs=100 * TOL)
    roll = r.events[0]["dy"]
    assert all(abs(e["dy"] - roll) <= 1e-6 for e in r.events[1:])
    last = r.points.rows[-1]
    assert last["dy"] == pytest.approx(0.0, abs=TOL) and abs(last["P"]) <= 10 * TOL


def test_the_jacobian_is_the_chain_rule(tailed):
    name, r, held = tailed
    for k, (p, u, _) in enumerate((held[0], held[-1])):
        assert _jacobian_gap(p, u) <= 1e-6, name
        assert _jacobian_gap(p, _off(p, u, 40 + k)) <= 1e-6, name


@pytest.mark.slow
def test_the_chain_comes_down_on_the_substrate_as_the_exact_elastica_does():
    """The chain (N = 41, 81, default loading), whose substrate simply pushes on
    whichever nodes reach it and whose springs pull its end nodes, pushed to
    dy = 0.12 on the symmetric scene (rolled from 0.092): within 4 % of the exact
    P, and at least three times closer to it than to an arch that passed through
    the substrate instead (12 % less). A loose check: the chain's end nodes come
    down on the substrate late and dynamically, and its P at 0.12 still rings by
    ~2 % (the virtual-work and geometry tests are the sharp ones)."""
    exact = run(dict(SYMMETRIC, load={"path": [0.0, 0.12]})).points.rows[-1]["P"]
    through = run(dict(SYMMETRIC, load={"path": [0.0, 0.12]},
                       contact={"substrate": False})).points.rows[-1]["P"]
    errs = []
    for n in (41, 81):
        c = run(dict(SYMMETRIC, load={"path": [0.0, 0.12]}, solver={"model": "chain"},
                     chain={"nodes": n}))
        row = c.points.rows[-1]
        assert row["dy"] == pytest.approx(0.12, abs=1e-9)
        # the chain's rod came down on the substrate beside its end nodes
        assert any(e["kind"] == "substrate_contact" and abs(e["s"]) < 1 for e in c.events)
        errs.append(abs(row["P"] / exact - 1))
    assert max(errs) <= 0.04
    assert abs(through / exact - 1) > 3 * max(errs)


def test_the_hand_over_gives_the_full_arch_s_answer(loop):
    """The symmetric scene run on the full arch throughout (solver.model = "full")
    rolls its spring ends at the same dy and has the same P at the waypoint, to
    tol: the half arch's hand-over loses nothing."""
    full = run(dict(SYMMETRIC, load={"path": [0.0, 0.14, 0.0]},
                    solver={"tol": TOL, "model": "full"}))
    assert full.status == 0
    rolls = [e for e in full.events if e["kind"] == "rolling_contact"]
    assert sorted(e["end"] for e in rolls) == ["left", "right"]
    for e in rolls:
        assert e["dy"] == pytest.approx(loop.events[0]["dy"], abs=1e-6)
    top = max(full.points.rows, key=lambda x: x["dy"])
    ref = max(loop.points.rows, key=lambda x: x["dy"])
    assert top["dy"] == pytest.approx(ref["dy"], abs=TOL)
    assert top["P"] == pytest.approx(ref["P"], abs=100 * TOL * max(1.0, ref["P"]))
    assert top["s_contact_left"] == pytest.approx(ref["s_contact_right"], abs=100 * TOL)


@pytest.fixture(scope="module")
def tips():
    return run(dict(SYMMETRIC, load={"path": [0.0, 0.3, 0.0]}))


def test_the_rolled_spring_tips_meet_on_the_axis_and_push_on_each_other(tips):
    """Pushed on, the symmetric arch's lifted tips meet on the axis (dy = 0.159) and
    push on each other (FullArchSpringTipsTouching), the push N growing; on the
    release they separate where N returns to zero, at the same dy, and the contacts
    unroll where they rolled. Checked apart from the equations solved: every
    touching row balances virtual work (neither the push nor the springs work:
    the tips do not move sideways); on dense DOP853 shapes the tips are on the axis
    and at one height, the arms clear of each other away from the tips and of the
    substrate away from the contacts."""
    from elastica_bvp.elastica.spring_tail import FullArchSpringTipsTouching
    r = tips
    assert r.status == 0, r.message
    kinds = [(e["kind"], e.get("ends")) for e in r.events]
    assert kinds == [("rolling_contact", None), ("self_contact", "tips"),
                     ("ends_separate", "tips"), ("unroll", None), ("unroll", None)]
    touch, apart = r.events[1], r.events[2]
    assert touch["followed"] and 0.15 < touch["dy"] < 0.17
    assert apart["dy"] == pytest.approx(touch["dy"], abs=1e-6)
    assert r.events[3]["dy"] == pytest.approx(r.events[0]["dy"], abs=1e-6)
    held = [(p, u) for p, u in r._states if isinstance(p, FullArchSpringTipsTouching)]
    assert len(held) >= 10
    N = np.array([p.observe(u)["N_contact"] for p, u in held])
    assert np.all(N >= -TOL) and N.max() > 0.5
    for p, u in held[::3]:
        assert _virtual_work_gap(p, u) <= 1e-6
        arms = _dense_arms(p, u)
        tip_r, tip_l = arms["right"][1][-1], arms["left"][1][-1]
        assert abs(tip_r[0]) <= 1e-9 and abs(tip_l[0]) <= 1e-9
        assert tip_r[1] == pytest.approx(tip_l[1], abs=1e-9) and tip_r[1] > 0
        # away from the tips (their last 0.05) and from the load point the arms
        # are apart
        (s_r, pts_r), (s_l, pts_l) = arms["right"], arms["left"]
        kr, kl = s_r < s_r[-1] - 0.05, s_l < s_l[-1] - 0.05      # every 8th sample
        sr, pr, sl, pl = s_r[kr][::8], pts_r[kr][::8], s_l[kl][::8], pts_l[kl][::8]
        far = (sl[:, None] + sr[None, :]) > 0.5
        gaps = np.linalg.norm(pl[:, None, :] - pr[None, :, :], axis=2)
        assert gaps[far].min() > 1e-3
        obs = p.observe(u)
        for end in ("right", "left"):
            s, pts = arms[end]
            away = np.abs(s - obs[f"s_contact_{end}"]) > 0.02
            assert pts[away, 1].min() > 0
    # the run's rows carry the push
    rows = [row for row in r.points.rows if row.get("N_contact") is not None]
    assert len(rows) == len(held)


def test_tips_whose_push_returns_to_zero_on_the_push_stop_the_run():
    """167.5 deg, k = 3.86 (a sweep scene): the tips meet at dy = 0.067 and push on
    each other, but their push returns to zero at dy = 0.399 with the loading
    still pushing. Released there the tips would cross: one Newton step of the
    free spring tails past the stop, along the loading, puts the right tip across
    the axis on dense DOP853 shapes. The run stops and says so."""
    from elastica_bvp.elastica.spring_tail import FullArchSpringTipsTouching
    from elastica_bvp.numerics.continuation import newton, tangent
    r = run({"arch": {"phi_deg": 167.54555462782096},
             "ends": {"support": "spring", "k": 3.8646674886403076},
             "load": {"path": [0.0, 0.41]}, "solver": {"tol": TOL}})
    assert r.status == 2
    assert "their push returns to zero, and released they would cross" in r.message
    stop = r.events[-1]
    assert stop["ends"] == "tips" and not stop["followed"] and 0.39 < stop["dy"] < 0.41
    p, u = r._states[-1]
    assert isinstance(p, FullArchSpringTipsTouching) and abs(p.push(u)) <= 10 * TOL * p.fh
    free, v = p.released(u)
    e = np.zeros(len(v))
    e[-1] = 1.0
    t = tangent(free, v, e / free.scale)
    t = t if t[-1] > 0 else -t
    out = newton(free, v + 1e-3 * t * free.scale, t, TOL)
    assert out is not None and free.observe(out[0])["dy"] > stop["dy"]
    assert _dense_arms(free, out[0])["right"][1][-1][0] < -1e-6


def test_tips_met_while_unloading_are_not_held(tips):
    """No run of the tests meets the tips with the loading undone. Asked directly at
    the touch of the push, with the loading reversed, the driver finds the push
    would fall below zero at once (held, the tips would pull on each other), and
    stops there, saying so."""
    from elastica_bvp.elastica.spring_tail import FullArchSpringTail, FullArchSpringTipsTouching
    from elastica_bvp.protocol import Driver
    i = next(i for i, (p, _) in enumerate(tips._states)
             if isinstance(p, FullArchSpringTipsTouching))
    p, u = tips._states[i]
    free, v = p.released(u)
    assert type(free) is FullArchSpringTail
    touch, w = FullArchSpringTipsTouching.start(free, v, {"s": (-1.0, 1.0)})
    drv = Driver(free, [free.observe(v)["dy"], 0.0], TOL)
    got = drv._spring_tips_meet(free, v, touch, w, -1.0)
    assert got[3] and drv.status == 2
    assert "pushing on each other they would have to pull" in drv.message


def test_the_touching_tips_jacobian_and_push_gradient_are_the_chain_rule(tips):
    """The touching tips' residual Jacobian, and the push's gradient that decides
    whether the touch holds, against central differences."""
    from elastica_bvp.elastica.spring_tail import FullArchSpringTipsTouching
    held = [(p, u) for p, u in tips._states if isinstance(p, FullArchSpringTipsTouching)]
    p, u = held[len(held) // 2]
    assert _jacobian_gap(p, u) <= 1e-6
    g = p.gradient(u, "N_contact")
    fd = np.empty(len(u))
    for i in range(len(u)):
        h = 1e-6 * p.scale[i]
        up, dn = np.array(u, dtype=float), np.array(u, dtype=float)
        up[i] += h
        dn[i] -= h
        fd[i] = (p.push(up) - p.push(dn)) / (2 * h)
    assert np.max(np.abs((g - fd) * p.scale)) <= 1e-6 * (1 + np.max(np.abs(fd * p.scale)))


def test_both_spring_tails_that_unroll_where_their_tips_would_land_again_fold_and_snap():
    """146.4 deg, k = 20, centred, held: both tails roll at dy = 0.177 and their
    contacts come back to their tips together at 0.556, where the tips would land
    again at once. The transitions are taken one end at a time, so the cycle is
    the pair's: it is a fold (both ends, "contact's unroll"; it used to stop as a
    dead end, -5), and the arch snaps at fixed dy. The jump releases energy (the
    held indenter does no work at fixed dy: bending plus the springs' k dx^2 / 2
    fall), and it lands on a mirror-symmetric state standing on both tips, every
    gap open, every point within tol."""
    r = run(dict(SYMMETRIC, arch={"phi_deg": 146.4}, ends={"support": "spring", "k": 20.0},
                 load={"path": [0.0, 0.57]}))
    assert r.status == 0, r.message
    (fold,) = [e for e in r.events if e["kind"] == "fold"]
    (snap,) = [e for e in r.events if e["kind"] == "snap"]
    assert fold["end"] == "both" and fold["at"] == "contact's unroll"
    assert snap["cause"] == "fold" and snap["dy_snap"] == fold["dy"] and snap["force_drop"] > 0
    (j,) = [j for j, row in enumerate(r.points.rows) if row.get("landing")]
    # the last state with both tails rolled, at the fold (the cycle's steps between
    # its transitions are 1e-9 long in dy)
    k = max(i for i, ((p, _), row) in enumerate(zip(r._states[:j], r.points.rows))
            if abs(row["dy"] - fold["dy"]) <= 1e-8 and len(p.spring_tails) == 2)
    (before, u), (landed, w) = r._states[k], r._states[j]
    assert max(before.unroll_margin(u, e) for e in ("left", "right")) < 1e-8
    # at fixed dy, to the events' location (the cycle's steps apart)
    assert landed.observe(w)["dy"] == pytest.approx(fold["dy"], abs=10 * TOL)
    spring = 20.0

    def potential(p, v):
        o = p.observe(v)
        return p.energy(v, 4001) + sum(0.5 * spring * o[f"dx_{e}"] ** 2 for e in ("left", "right"))

    assert potential(landed, w) < potential(before, u)
    assert not landed.rolling_ends and landed.is_mirror_symmetric(w, 1e-6)
    assert all(g > 0 for g in landed.contact_gaps(w).values())
    assert max(r.points["residual"]) <= TOL


DEEP_SPRING = {"arch": {"phi_deg": 173.37970067112064},
               "ends": {"support": "spring", "k": 7.87549501545791},
               "load": {"indenter": "held", "path": [0.0, 0.5428235918915396, 0.09505771254024341]}}


def _fold_and_after(tol):
    r = run({**DEEP_SPRING, "solver": {"tol": tol}})
    assert r.status == 2, r.message
    k = next(i for i, e in enumerate(r.events) if e["dy"] > 0.5)
    return r, r.events[k:]


def test_spring_tips_paired_short_of_their_switch_fold_as_they_do_at_it():
    """173.4 deg, k = 7.9, centred, held (releases tolerance sweep, seed 341): both
    tails roll, and at dy = 0.5198 their contacts come back to their tips
    together, where both branches turn back (a fold: rolled, the contacts would
    pass the tips; on the tips, the tips would turn below the substrate). At tol
    1e-6 the ends were paired 1e-7 in dy short of that switch, where the tips'
    margins were 3.7e-7: clear on both sides of the 1e-6 probe that reads which
    way the tips' branch enters, so the branch was taken on the way the control
    went, and the run took a branch point at the tips and a snap along the sway.
    Now a margin within 100 tol of its zero is read by which way it grows, and
    tol 1e-6 folds and snaps as 1e-9 does.

    Checked: the same events after the switch at both tols, each at its dy to
    100 tol of 1e-6; at tol 1e-9 the fold's last rolled state is at the switch,
    both contacts at their tips (unroll margin within 100 tol)."""
    loose, after_loose = _fold_and_after(1e-6)
    tight, after_tight = _fold_and_after(1e-9)
    kinds = [(e["kind"], e.get("end")) for e in after_tight]
    assert kinds[:2] == [("fold", "both"), ("snap", None)]
    assert [(e["kind"], e.get("end")) for e in after_loose] == kinds
    for a, b in zip(after_loose, after_tight):
        assert a["dy"] == pytest.approx(b["dy"], abs=100 * 1e-6)
    fold = after_tight[0]
    rolled = [(p, u) for (p, u), row in zip(tight._states, tight.points.rows)
              if abs(row["dy"] - fold["dy"]) <= 1e-8 and len(p.spring_tails) == 2]
    p, u = rolled[-1]
    assert max(abs(p.unroll_margin(u, e)) for e in ("left", "right")) <= 100 * 1e-9
