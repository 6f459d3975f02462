"""Paths of a snap's search, and of touching tips, that the random-scene sweeps
meet (benchmarks/random_scenes.py: the scene is named by its focus, seed and
index) and no other test took: where the strict search finds no landing and the
sequential route does; where the branches a search follows close in a loop;
where a search walks its whole length without a landing; where touching tips'
push returns to zero with the tails overlapping. Each run must end honestly: a
landing that obeys statics, or a stop that says why, with no jumped branch. The
two scenes of the loop and the length now land (their searches go on along the
symmetric branch at a sway's branch point); with that rule put back they still
take the old routes, which test the two stops."""
import re

import numpy as np
import pytest

from elastica_bvp import contact_rules, run
from elastica_bvp.snap_search import SnapSearch

# offcentre, seed 4, scene 20: the right (far) end slips first, unstably; on the
# search the left end reaches its limit too
TWO_END_JUMP = {"arch": {"phi_deg": 93.5731945695806},
                "ends": {"support": "friction", "mu": 0.7349796945146126},
                "load": {"path": [0.0, 0.36], "offset": -0.08297952802570949,
                         "indenter": "held"},
                "solver": {"tol": 1e-8}}


def test_a_strict_search_without_a_landing_is_taken_back_and_the_sequential_route_lands(
        monkeypatch):
    """The strict search (each end stuck as soon as friction allows) finds no landing
    here; it is taken back whole and the sequential route searched instead
    (snap_search.py). What is left must be one snap whose landing obeys statics."""
    rewound = []
    original = SnapSearch._rewind

    def spy(self, *a):
        rewound.append(self.status)
        return original(self, *a)
    monkeypatch.setattr(SnapSearch, "_rewind", spy)
    r = run(TWO_END_JUMP)
    tol, mu = 1e-8, TWO_END_JUMP["ends"]["mu"]
    assert rewound == [-2], "the scene no longer takes this path"
    assert r.status == 0, r.message
    assert "no landing" not in r.message and r.points["residual"].max() <= tol
    (snap,) = [e for e in r.events if e["kind"] == "snap"]
    assert snap["route"] == "sequential" and snap["path_obeys_friction"] is False
    assert snap["ends_slipping"] == ["left", "right"]
    rows = r.points.rows
    k = next(i for i, row in enumerate(rows) if row["dy"] >= snap["dy_snap"] - tol)
    # before: both ends stuck, inside their cones; the far (right) end carries less
    # of the load and meets its cone first, at the snap's dy (to the solver's tol)
    for row in rows[:k + 1]:
        assert row["state_left"] == row["state_right"] == "stuck"
        for end in ("left", "right"):
            assert abs(row[f"fx_{end}"]) <= mu * row[f"fy_{end}"] * (1 + 1e-9)
    at = rows[k]
    assert abs(at["fx_right"] / at["fy_right"]) == pytest.approx(mu, abs=1e3 * tol)
    assert at["fy_right"] < at["fy_left"]
    # the landing, at the same dy: both ends slipping out on their cones' edge,
    # pressed down, with the force dropped
    land = rows[k + 1]
    assert land["dy"] == pytest.approx(snap["dy_snap"], abs=tol)
    assert land["state_left"] == land["state_right"] == "slip_out"
    for end in ("left", "right"):
        assert land[f"fy_{end}"] > 0 and -land[f"fx_{end}"] == pytest.approx(
            mu * land[f"fy_{end}"], rel=1e-9)
        assert land[f"dx_{end}"] > 0.2      # both feet thrown outward
    assert snap["P_after"] < 0.3 * snap["P_before"]


@pytest.mark.slow
def test_the_chain_jumps_the_way_the_sequential_route_says():
    """Where statics leaves the route of the two-end jump open, the paper's damped
    chain decides it (~30 s): the far end slips first where the exact elastica says,
    both ends then jump together, and the arch lands on the exact branch."""
    exact = run(TWO_END_JUMP)
    chain = run({**TWO_END_JUMP, "solver": {"model": "chain"}})
    assert exact.status == 0 and chain.status == 0, chain.message
    first = [next(e for e in r.events if e["kind"] == "stick_to_slip")
             for r in (exact, chain)]
    assert first[1]["end"] == first[0]["end"] == "right"
    # the chain's discretisation (N = 41) and loading speed, not a tolerance
    assert first[1]["dy"] == pytest.approx(first[0]["dy"], rel=0.01)
    assert first[1]["P"] == pytest.approx(first[0]["P"], rel=0.02)
    snaps = [next(e for e in r.events if e["kind"] == "snap") for r in (exact, chain)]
    assert snaps[1]["ends_slipping"] == snaps[0]["ends_slipping"] == ["left", "right"]
    assert snaps[1]["P_before"] == pytest.approx(snaps[0]["P_before"], rel=0.02)
    # at the last waypoint, settled: the landed branch's force
    end = [r.points.rows[-1] for r in (exact, chain)]
    assert end[1]["settled"] and end[1]["P"] == pytest.approx(end[0]["P"], rel=0.05)


def _ends_at_the_fold_without_a_jump(r, fold, tol):
    """A stop at a fold's search (-2): the table ends at the fold, every row within
    tol, no snap after the fold."""
    assert r.status == -2, r.message
    assert "Only dynamics can say what happens next" in r.message
    assert r.points["dy"][-1] == pytest.approx(fold["dy"], abs=10 * tol)
    assert r.points["residual"].max() <= tol
    after = r.events[r.events.index(fold):]
    assert not [e for e in after if e["kind"] == "snap"]
    assert not np.isnan(r.points["P"]).any()


def _lands_where_a_held_indenter_is(scene, tol):
    """With the search going on along the symmetric branch at a sway's branch
    point (``snap_search.ONTO_SYMMETRIC``): the run completes, and the snap whose
    search met that point lands on the branch a held indenter follows (its P at
    that dy, to tol)."""
    r = run(scene)
    assert r.status == 0, r.message
    i = next(i for i, e in enumerate(r.events) if e["kind"] == "branch_point"
             and e.get("during") == "snap" and e["rejoined"])
    snap = next(e for e in r.events[i:] if e["kind"] == "snap")
    assert snap["cause"] == "fold"
    held = run({**scene, "load": {"path": [0.0, snap["dy_snap"]], "indenter": "held"},
                "solver": {"tol": tol}})
    assert held.status == 0 and held.points.rows[-1]["x_p"] == 0.0
    assert snap["P_after"] == pytest.approx(held.points.rows[-1]["P"],
                                            abs=10 * tol * snap["P_after"])


def test_a_search_whose_branches_close_in_a_loop_stops_and_says_so(monkeypatch):
    """pinned, seed 6, scene 46: a 165.6 deg hinged arch under a free indenter sways
    and lies down on one side; pushed on, its branch folds in dy. The search from
    the fold meets the other rod lying down, and then a branch point of the
    symmetric branch (both rods lying), past which that branch is stable: it lands
    there, where a held indenter's run is.

    Through that point the search used to go on into the mirror image (the other
    rod lying) and back, and return to a state it had passed: no landing along
    those branches, and the loop detector stopped the run (-2) instead of
    circling. That route, with the rule put back, still tests the detector."""
    from elastica_bvp import snap_search

    scene = {"arch": {"phi_deg": 165.64792868648638}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.48254443340605935, 0.23184049665242756],
                      "indenter": "free"}, "solver": {"tol": 1e-8}}
    _lands_where_a_held_indenter_is(scene, 1e-8)
    monkeypatch.setattr(snap_search, "ONTO_SYMMETRIC", False)
    r = run(scene)
    fold = next(e for e in r.events if e["kind"] == "fold")
    _ends_at_the_fold_without_a_jump(r, fold, 1e-8)
    assert "close in a loop without a landing" in r.message
    on_search = [e for e in r.events if e.get("during") == "snap"]
    # the search lays each rod down and lifts it again: through the mirror image
    assert {(e["kind"], e["end"]) for e in on_search} >= {
        ("lying_contact", "left"), ("lying_released", "left"),
        ("lying_contact", "right"), ("lying_released", "right")}
    # and it comes back: its branch's last state is one it passed before
    (branch,) = r.unstable
    rows = branch.rows
    last = np.array([rows[-1][c] for c in ("dy", "P", "fy_left", "fy_right")])
    seen = [np.array([row[c] for c in ("dy", "P", "fy_left", "fy_right")])
            for row in rows[:-2]]
    assert min(np.abs(s - last).max() for s in seen) <= 1e-6 * max(1.0, abs(last[1]))


def test_a_search_without_a_landing_within_its_length_stops_and_says_so(monkeypatch):
    """pinned, seed 6, scene 52: a 174.9 deg hinged arch, pushed past a snap and
    released; on the way back its branch folds, and the search from the fold goes
    back along the sway to a branch point of the symmetric branch and lands on
    that, where a held indenter's run is.

    Through that point the search used to walk its whole length (MAX_SNAP_LENGTH
    of scaled arclength) without crossing the control again, and the run stopped
    (-2), saying how far it looked. With that rule put back, the route now meets
    the mirror image of the state it left (its shots by the lying rod are in
    closed form since the separatrix's own formulas, a little off the
    integrated ones), and the stop says so; either way no landing is made up.
    The length's limit itself is tested on the push's own search, which needs
    more than 2 of scaled arclength to land: allowed 2, it stops at its fold and
    says how far it looked."""
    from elastica_bvp import snap_search

    scene = {"arch": {"phi_deg": 174.92137185139478}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.21466065636236795, 0.09241677038078734],
                      "indenter": "free"}, "solver": {"tol": 1e-6}}
    _lands_where_a_held_indenter_is(scene, 1e-6)
    with monkeypatch.context() as m:
        m.setattr(snap_search, "ONTO_SYMMETRIC", False)
        r = run(scene)
    fold = [e for e in r.events if e["kind"] == "fold" and not e.get("during")][-1]
    _ends_at_the_fold_without_a_jump(r, fold, 1e-6)
    assert "came back to the state the snap started from" in r.message \
        or re.search(r"Searched ([0-9.]+) of scaled arclength", r.message)
    # the push's own snap, before the release, landed
    assert [e["kind"] for e in r.events].count("snap") == 1

    monkeypatch.setattr(snap_search, "MAX_SNAP_LENGTH", 2.0)
    r = run(scene)
    fold = [e for e in r.events if e["kind"] == "fold" and not e.get("during")][-1]
    _ends_at_the_fold_without_a_jump(r, fold, 1e-6)
    assert [e["kind"] for e in r.events].count("snap") == 0
    searched = re.search(r"Searched ([0-9.]+) of scaled arclength", r.message)
    assert searched and float(searched.group(1)) >= 2.0


def test_touching_tips_whose_push_returns_to_zero_over_overlapping_tails_stop():
    """all, seed 5, scene 183: a 161.6 deg frictionless arch under a free indenter
    folds until its tips touch on the axis, and is pushed on them; the push between
    the tips then returns to zero with the free tails overlapping, and no hold of
    one tip on the other's tail goes on with the loading. The stop (status 2) lies
    where the tips' push, extrapolated from the rows before, reaches zero. The
    arch sways first (dy = 0.0086: nothing holds it sideways); it is followed on
    its symmetric branch (``follow = "symmetric"``)."""
    scene = {"arch": {"phi_deg": 161.58876977655555}, "ends": {"support": "frictionless"},
             "load": {"path": [0.0, 0.4407080031664484], "indenter": "free"},
             "solver": {"tol": 1e-8, "follow": "symmetric"}}
    r = run(scene)
    assert r.status == 2, r.message
    assert "free tails would still overlap" in r.message
    touch, stop = [e for e in r.events if e["kind"] == "self_contact"]
    assert touch["followed"] is True and stop["followed"] is False
    dy, N = r.points["dy"], r.points["N_tips"]
    held = dy > touch["dy"] + 1e-6
    assert (N[held][:-1] > 0).all()
    assert abs(N[-1]) <= 1e-8 * r.points["P"][-1]
    # a quadratic through the last three rows before the stop puts N = 0 there
    c = np.polyfit(dy[-4:-1], N[-4:-1], 2)
    roots = [x.real for x in np.roots(c) if abs(x.imag) < 1e-12 and x.real > dy[-2]]
    assert min(roots) == pytest.approx(dy[-1], abs=2e-3)
    assert r.points["residual"].max() <= 1e-8


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_search_back_at_the_state_it_started_from_is_no_landing(tol, monkeypatch):
    """pinned, seed 114 (a tolerance sweep's scene): a 167.1 deg hinged arch under a
    free indenter, pushed and released nearly to rest; on the way down its
    symmetric branch meets the sway point of the push (dy = 0.0034) and snaps. The
    search follows the sway up, comes back down to the state where both hinges
    touch, and along the symmetric branch to the control it left: the crossing
    there is the snap's own start (P the same to 6e-6 at tol 1e-6, to 0 at 1e-9),
    which it "landed" on, a snap with no force drop. A crossing with the force
    the snap started with is its start or the start's mirror image, no landing:
    the run stops (-2) and says so, at both tolerances alike. (That release, down
    the symmetric branch from where both hinges touch, is now taken along the
    push's sway instead, as that stretch is unstable to it: test_full_arch's
    test_a_release_onto_a_stretch_unstable_to_sidesway_goes_back_along_the_sway;
    with the old rule put back, the release still takes this route.)"""
    monkeypatch.setattr(contact_rules, "SWAY_AT_RELEASE", False)
    scene = {"arch": {"phi_deg": 167.10455491042094}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.3179077412755096, 0.0024163863469313616],
                      "indenter": "free"}, "solver": {"tol": tol}}
    r = run(scene)
    assert r.status == -2 and "came back to the state the snap started from" in r.message
    path = [e for e in r.events if not e.get("during")]
    bp = path[-1]
    assert bp["kind"] == "branch_point" and bp["followed"] == "bifurcating"
    assert bp["dy"] == pytest.approx(r.events[0]["dy"], abs=10 * tol)    # the push's
    # the table ends where the search began: one step off the branch point along
    # the sway (1e-3 scaled), which moves dy at second order
    assert r.points["dy"][-1] == pytest.approx(bp["dy"], abs=1e-6)
    assert r.points["residual"].max() <= tol
    snaps = [e for e in r.events if e["kind"] == "snap"]
    assert all(abs(e["force_drop"]) > 100 * tol * e["P_before"] for e in snaps)


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_stick_slip_cycle_is_seen_at_every_tol(tol):
    """offcentre, seed 121 (the tolerance sweep): a 135.3 deg friction arch
    (mu = 0.166) pushed far off centre (e/R = 0.49) under a held indenter snaps as
    its right end slips; on the search the left end's slip velocity reverses at
    dy = 0.1724, and stuck it is at its friction limit at once: at one point the
    rules cycle (slip, stick, slip). A cycle was a state passed before to 9
    digits; each round is located to tol, so at tol 1e-6 each landed 8e-6 off the
    last in P, the cycle went unseen, and after two rounds the other end stuck
    and the search "landed" (status 0); at 1e-9 the cycle was seen (-2). The same
    state is now the same to 100 tol: -2 at both, at the same point, said."""
    scene = {"arch": {"phi_deg": 135.26144755887387},
             "ends": {"support": "friction", "mu": 0.16565434078360033},
             "load": {"path": [0.0, 0.49822724996455137], "offset": 0.4900251481810087,
                      "indenter": "held"}, "solver": {"tol": tol}}
    r = run(scene)
    assert r.status == -2 and "The stick/slip rules cycle at dy = 0.17235" in r.message
    toggles = [e for e in r.events if e.get("during") == "snap" and e.get("end") == "left"
               and e["kind"] in ("slip_to_stick", "stick_to_slip") and e["dy"] > 0.17]
    assert len(toggles) <= 3                 # one round, then the cycle is seen
    # each round restarts on the cone's edge, where the margin is noise, and its
    # limit is met again within the 100 tol the cycle's rule compares states to
    # (3e-8 in dy at tol 1e-9 with some CPUs' BLAS kernels, 3e-9 with others)
    assert max(e["dy"] for e in toggles) - min(e["dy"] for e in toggles) <= 100 * tol

