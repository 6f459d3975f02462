"""The full arch: equals the half arch on symmetric scenes, sidesway branch points,
off-centre loading, push-release cycles, clamped supports."""
import json
import math

import numpy as np
import pytest

from elastica_bvp import linear, run
from elastica_bvp.numerics.continuation import tangent
from elastica_bvp.protocol import Driver

TOL = 1e-8


def sc(phi_deg, ends, path, **kw):
    load = {"path": list(path)}
    solver = {"tol": kw.pop("tol", TOL)}
    for k in ("offset", "indenter", "protocol", "control"):
        if k in kw:
            load[k] = kw.pop(k)
    for k in ("model", "follow", "method"):
        if k in kw:
            solver[k] = kw.pop(k)
    out = {"arch": {"phi_deg": phi_deg}, "ends": ends, "load": load, "solver": solver}
    out.update(kw)
    return out


def at(r, dy, col="P"):
    i = int(np.argmin(np.abs(r.points["dy"] - dy)))
    assert abs(r.points["dy"][i] - dy) < 1e-9, "waypoint missing"
    return r.points[col][i]


@pytest.mark.parametrize("ends", [{"support": "friction", "mu": 0.4}, {"support": "pinned"},
                                  {"support": "spring", "k": 10.0}])
def test_half_arch_equals_full_arch(ends):
    path = [0, 0.15, 0.45]
    half = run(sc(110, ends, path))
    full = run(sc(110, ends, path, model="full"))
    assert half.model.startswith("half") and full.model.startswith("full")
    assert half.status == full.status == 0
    fs = 0.1 * float(linear.K_pin(math.radians(110)))
    for w in path[1:]:
        assert abs(at(half, w) - at(full, w)) <= 10 * TOL * max(fs, abs(at(full, w)))
        assert at(full, w, "dx_left") == pytest.approx(at(full, w, "dx_right"), abs=10 * TOL)
        assert abs(at(full, w, "Q")) < 10 * TOL * fs
    kinds = lambda r: [e["kind"] for e in r.events if e["kind"] in ("snap", "stick_to_slip")]
    assert ("snap" in kinds(half)) == ("snap" in kinds(full))


def test_sidesway_of_the_hinged_arch_under_a_free_indenter():
    path = [0, 0.2]
    ends = {"support": "pinned"}
    free = run(sc(110, ends, path, indenter="free"))
    bps = [e for e in free.events if e["kind"] == "branch_point"]
    assert len(bps) == 1 and bps[0]["symmetry"] == "antisymmetric"
    assert bps[0]["followed"] == "bifurcating"
    assert "full_arch from the branch point (dy = " in free.model
    # the full arch finds the same point by an independent test: the sign of
    # its bordered Jacobian's determinant, with the kernel's symmetry
    full = run(sc(110, ends, [0, 0.1], indenter="free", model="full", follow="symmetric"))
    fb = [e for e in full.events if e["kind"] == "branch_point"]
    assert len(fb) == 1 and fb[0]["symmetry"] == "antisymmetric"
    # The full arch is symmetric only up to its integration error eps (its halves are
    # shot separately), which unfolds the pitchfork: the bordered determinant's root
    # moves by O(sqrt(eps)), eps ~ rtol = 1e-2 tol (observed: 4.5e-7). The half arch
    # is symmetric by construction and has no such shift.
    assert fb[0]["dy"] == pytest.approx(bps[0]["dy"], abs=math.sqrt(1e-2 * TOL))
    # well before the frictional snap of the paper (dy = 0.32, P = 26.3) ...
    assert bps[0]["dy"] < 0.15 and bps[0]["P"] < 15
    # ... and the asymmetric branch is much softer than the symmetric one
    sym = run(sc(110, ends, path, indenter="free", follow="symmetric"))
    assert [e["kind"] for e in sym.events] == ["branch_point"]
    assert free.points["P"][-1] < 0.8 * sym.points["P"][-1]
    assert abs(free.points["x_p"][-1]) > 0.1             # the indenter point sways sideways
    # both routes onto the asymmetric branch give the same answer
    full_b = run(sc(110, ends, path, indenter="free", model="full"))
    assert full_b.points["P"][-1] == pytest.approx(free.points["P"][-1], rel=10 * TOL)
    # with the indenter held, the same arch stays symmetric
    held = run(sc(110, ends, path, indenter="held"))
    assert not [e for e in held.events if e["kind"] == "branch_point"]
    assert held.points["P"][-1] == pytest.approx(sym.points["P"][-1], rel=10 * TOL)


def test_off_centre_indentation():
    """e/R = 0.077, Phi = 110, mu = 0.4. Close to the centred response at first;
    the end farther from the indenter carries less of the load, so it is the
    first to reach |Fx/Fy| = mu (statics, not a fitted number)."""
    cen = run(sc(110, {"support": "friction", "mu": 0.4}, [0, 0.05, 0.6]))
    off = run(sc(110, {"support": "friction", "mu": 0.4}, [0, 0.05, 0.6], offset=0.077))
    assert off.model.startswith("full_arch (off-centre")
    assert off.status == 0, off.message
    assert at(off, 0.05) == pytest.approx(at(cen, 0.05), rel=0.02)
    first = [e for e in off.events if e["kind"] == "stick_to_slip"][0]
    assert first["end"] == "left"
    pre = off.points["dy"] < first["dy"]
    assert np.all(off.points["fy_left"][pre][1:] < off.points["fy_right"][pre][1:])
    snaps = [e for e in off.events if e["kind"] == "snap"]
    assert snaps and all(s["force_drop"] > 0 for s in snaps)
    assert snaps[0]["dy_snap"] < [e for e in cen.events if e["kind"] == "snap"][0]["dy_snap"]
    for e in off.events:
        if e["kind"] in ("stick_to_slip", "slip_to_stick"):
            assert e["end"] in ("left", "right")


def test_the_near_end_slips_first_only_at_the_chains_loading_rate():
    """Phi = 110, mu = 0.4, e/R = 0.077 under a free indenter (a node displaced
    vertically, its x free). Quasi-statically (the exact elastica) the arch sways,
    and the near end's |fx/fy| peaks just below mu, at 0.390 near dy = 0.105: it
    does not slip there. The discrete chain (a damped dynamic simulation, as the
    paper's) at its default loading speed, 0.02, lags behind the slow sway near the
    imperfect sidesway point, and its near end reaches mu at dy ~ 0.1 and slips
    first, the order the paper reports. Four times slower it does not, and its
    ratio at dy = 0.1 comes within 0.005 of the exact one (N = 51 puts a node at
    the load point)."""
    base = {"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
            "load": {"path": [0, 0.1, 0.115], "offset": 0.077, "indenter": "free"}}
    exact = run(dict(base, solver={"tol": TOL}))
    assert exact.status == 0 and max(exact.points["residual"]) <= TOL
    assert not [e for e in exact.events if e["kind"] == "stick_to_slip"]
    ratio = -exact.points["fx_right"][1:] / exact.points["fy_right"][1:]
    assert 0.385 < ratio.max() < 0.4 - 0.005
    at_01 = -at(exact, 0.1, "fx_right") / at(exact, 0.1, "fy_right")

    def chain(rate):
        return run(dict(base, solver={"model": "chain"},
                        chain={"nodes": 51, "rate": rate}))

    fast = chain(0.02)
    first = [e for e in fast.events if e["kind"] == "stick_to_slip" and e["dy"] > 0.01]
    assert first and first[0]["end"] == "right" and 0.09 < first[0]["dy"] < 0.11
    slow = chain(0.005)
    assert not [e for e in slow.events if e["kind"] == "stick_to_slip" and e["dy"] > 0.01]
    row = min(slow.points.rows, key=lambda r: abs(r["dy"] - 0.1))
    assert abs(row["dy"] - 0.1) < 1e-9
    assert -row["fx_right"] / row["fy_right"] == pytest.approx(at_01, abs=0.005)


FREE_077 = {"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
            "load": {"path": [0, 0.45], "offset": 0.077, "indenter": "free"}}


def test_quasi_statically_a_free_indenter_has_the_near_end_slip_first_then_one_snap():
    """The paper's scene under a free indenter, followed on: past the sway (the
    test above) the load point slides over the other half (x_p < -0.3), the far
    (left) end rolls onto its rod and takes most of the load, and the right end,
    nearer the load point along the arch but by then the one carrying least, is
    the first to reach mu, at dy ~ 0.389. Its slip softens the arch (P falls),
    until the left end's contact rolls back to its tip where the tip would land
    again at once: a fold (test_hard_cases), whose snap's search finds no landing
    (-2). The chain (N = 51, solver.dead_end) takes the jump from there: one snap, with a force drop of more than half, and the path back
    on the exact elastica, where the left end slips later without a snap. The
    friction checks are made on the rows: the left end stays inside its cone
    (|fx/fy| <= 0.389, at the first touch) until after the snap."""
    mu = 0.4
    r = run(dict(FREE_077, solver={"tol": TOL, "dead_end": "chain"}, chain={"nodes": 51}))
    assert r.status == 0, r.message
    exact = [row for row in r.points.rows if row["model"] != "chain"]
    slips = [e for e in r.events if e["kind"] == "stick_to_slip"]
    first = slips[0]
    assert first["end"] == "right" and 0.38 < first["dy"] < 0.40
    roll = [e for e in r.events if e["kind"] == "rolling_contact"][0]
    assert roll["end"] == "left" and roll["dy"] < first["dy"]
    before = [row for row in exact if row["dy"] <= first["dy"]]
    assert max(-row["fx_left"] / row["fy_left"] for row in before[1:]) < mu - 0.01
    assert -before[-1]["fx_right"] / before[-1]["fy_right"] == pytest.approx(mu, abs=10 * TOL)
    assert before[-1]["x_p"] < -0.3 and before[-1]["fy_right"] < 0.3 * before[-1]["fy_left"]
    (fold,) = [e for e in r.events if e["kind"] == "fold"]
    assert fold["end"] == "left" and fold["at"] == "contact's unroll"
    (off,) = [e for e in r.events if e["kind"] == "handoff"]
    assert off["exact_status"] == -2 and off["dy"] == fold["dy"]
    assert off["P"] < 0.9 * first["P"]     # the slip softens
    (snap,) = [e for e in r.events if e["kind"] == "snap"]
    assert snap["model"] == "chain" and snap["force_drop"] > 0.5 * snap["P_before"]
    assert snap["dy_snap"] == pytest.approx(off["dy"], abs=0.02)
    (back,) = [e for e in r.events if e["kind"] == "handback"]
    later = [e for e in slips if e["dy"] > back["dy"] and e.get("model") != "chain"]
    assert later and later[0]["end"] == "left"
    assert all(row["residual"] <= TOL for row in r.points.rows if row["model"] != "chain")


@pytest.mark.slow
def test_the_slow_chain_under_a_free_indenter_slips_the_right_end_where_the_exact_does():
    """The paper's method alone, from the start, four times slower than its
    default loading (0.005, where the early right-end slip of the sway is gone):
    the right end reaches mu at dy within 0.02 of the exact model's 0.389, and
    then the arch snaps once with both ends slipping (~90 s), within 0.03 past
    the exact fold. Before the snap the left end, rolled onto its rod, stays
    stuck, as in the exact model (its end node moves with the curling tail; the
    end's state is its contact's, test_chain)."""
    r = run(dict(FREE_077, solver={"model": "chain"}, chain={"nodes": 51, "rate": 0.005}))
    assert r.status == 0, r.message
    snaps = [e for e in r.events if e["kind"] == "snap"]
    assert len(snaps) == 1 and sorted(snaps[0]["ends_slipping"]) == ["left", "right"]
    right = [e for e in r.events if e["kind"] == "stick_to_slip" and e["end"] == "right"
             and e["dy"] > 0.01]
    assert right and right[0]["dy"] == pytest.approx(0.389, abs=0.02)
    assert right[0]["dy"] < snaps[0]["dy_snap"]
    assert 0.0 < snaps[0]["dy_snap"] - 0.3985 < 0.03       # the exact fold
    assert not [e for e in r.events if e["kind"] == "stick_to_slip" and e["end"] == "left"
                and e["dy"] < snaps[0]["dy_snap"]]


# as FREE_077, with mu = 0.5, where the snap from the fold at the far end's unroll
# lands (examples/free_indenter_unroll_fold.toml; the off-centre sweep's seed 3 has
# one such scene)
FOLD_LANDS = {"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.5},
              "load": {"path": [0.0, 0.5], "offset": 0.077, "indenter": "free"}}


def test_the_snap_from_a_fold_at_an_unroll_releases_energy_and_lands_admissibly():
    """Free indenter, mu = 0.5: past the near (right) end's slip the far end's
    rolled contact comes back to its tip where the tip would land again: a fold
    (test_hard_cases checks one from the models' tangents), with no friction mode
    set obeying the law on the branch back, as the fold and its snap say. The
    jump, at fixed dy, releases elastic energy (the free indenter does no work,
    friction only takes), and it lands on an admissible state: both ends on the
    substrate inside their cones, the slipping one on its edge, every gap open,
    every point within tol."""
    mu = FOLD_LANDS["ends"]["mu"]
    r = run(dict(FOLD_LANDS, solver={"tol": TOL}))
    assert r.status == 0, r.message
    (fold,) = [e for e in r.events if e["kind"] == "fold"]
    (snap,) = [e for e in r.events if e["kind"] == "snap"]
    assert fold["end"] == "left" and fold["at"] == "contact's unroll"
    assert fold["obeys_friction"] is False and snap["path_obeys_friction"] is False
    assert snap["cause"] == "fold" and snap["dy_snap"] == fold["dy"]
    assert snap["force_drop"] > 0.5 * snap["P_before"]
    (j,) = [j for j, row in enumerate(r.points.rows) if row.get("landing")]
    k = max(i for i, row in enumerate(r.points.rows[:j]) if row["dy"] == fold["dy"])
    (before, u), (landed, w) = r._states[k], r._states[j]
    assert "left" in before.rolling_ends and before.unroll_margin(u, "left") < 1e-8
    assert landed.observe(w)["dy"] == pytest.approx(fold["dy"], abs=1e-9)
    assert landed.energy(w, 4001) < before.energy(u, 4001)
    row = r.points.rows[j]
    for end in ("left", "right"):
        assert row[f"fy_{end}"] > 0 and abs(row[f"fx_{end}"]) <= mu * row[f"fy_{end}"] + 10 * TOL
        if row[f"state_{end}"].startswith("slip"):
            assert abs(row[f"fx_{end}"]) == pytest.approx(mu * row[f"fy_{end}"], abs=10 * TOL)
    assert not landed.rolling_ends and all(g > 0 for g in landed.contact_gaps(w).values())
    assert max(r.points["residual"]) <= TOL


@pytest.mark.slow
def test_the_chain_snaps_at_the_fold_of_an_unroll_and_comes_to_the_exact_force():
    """The paper's method on the same scene, four times slower than its default
    loading (0.005, so that it lags the quasi-static path little): its right end
    slips within 0.01 of the exact dy, it snaps once within 0.01 past the exact
    fold, and at the end of the path its P is the exact one within the chain's
    error (1 %; N = 51). (~70 s)"""
    exact = run(dict(FOLD_LANDS, solver={"tol": TOL}))
    chain = run(dict(FOLD_LANDS, solver={"model": "chain"}, chain={"nodes": 51, "rate": 0.005}))
    assert chain.status == 0, chain.message
    (fold,) = [e for e in exact.events if e["kind"] == "fold"]
    (snap,) = [e for e in chain.events if e["kind"] == "snap"]
    assert 0.0 <= snap["dy_snap"] - fold["dy"] < 0.01
    slip = [e for e in chain.events if e["kind"] == "stick_to_slip" and e["end"] == "right"]
    first = [e for e in exact.events if e["kind"] == "stick_to_slip"][0]
    assert slip and slip[0]["dy"] == pytest.approx(first["dy"], abs=0.01)
    assert chain.points["dy"][-1] == pytest.approx(exact.points["dy"][-1])
    assert chain.points["P"][-1] == pytest.approx(exact.points["P"][-1], rel=0.01)


def test_the_chain_with_a_held_indenter_has_the_far_end_first_and_one_snap():
    """The paper's own method on the paper's scene (Phi = 110, mu = 0.4, e/R = 0.077):
    the discrete chain (N = 51) with the load node displaced, its x held, at the
    default loading speed. Like the exact elastica, and unlike the paper's Fig. 5d,
    the far (left) end reaches mu first, and there is one snap, in which both ends
    slip. The chain's friction limit and snap onset are within 0.01 of dy of the
    exact ones (its error at N = 51, and the loading going on during the jump)."""
    base = {"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
            "load": {"path": [0, 0.4], "offset": 0.077, "indenter": "held"}}
    exact = run(dict(base, solver={"tol": TOL}))
    chain = run(dict(base, solver={"model": "chain"}, chain={"nodes": 51}))
    assert exact.status == 0 and chain.status == 0, (exact.message, chain.message)
    for r in (exact, chain):
        first = [e for e in r.events if e["kind"] == "stick_to_slip" and e["dy"] > 0.01][0]
        snaps = [e for e in r.events if e["kind"] == "snap"]
        assert first["end"] == "left"
        assert len(snaps) == 1 and sorted(snaps[0]["ends_slipping"]) == ["left", "right"]
        assert snaps[0]["force_drop"] > 0.5 * snaps[0]["P_before"]
    e_first, c_first = ([e for e in r.events if e["kind"] == "stick_to_slip" and e["dy"] > 0.01][0]
                        for r in (exact, chain))
    assert c_first["dy"] == pytest.approx(e_first["dy"], abs=0.01)
    e_snap, c_snap = ([e for e in r.events if e["kind"] == "snap"][0] for r in (exact, chain))
    assert c_snap["dy_snap"] == pytest.approx(e_snap["dy_snap"], abs=0.01)
    assert c_snap["P_before"] == pytest.approx(e_snap["P_before"], rel=0.03)


@pytest.mark.parametrize("offset,snaps_expected", [(0.11, 1), (0.128, 2)])
def test_off_centre_snap_splits_in_two_beyond_a_threshold(offset, snaps_expected):
    """Phi = 110, mu = 0.4. At e/R = 0.11 the far end's unstable slip drags the
    near end along: one snap. From e/R ~ 0.12 the landing with only the far end
    slipping is admissible (the near end inside its cone), and the near end
    snaps later on its own: two snaps, each with its force drop, the second
    landing near the centred one's force. (Before the stick/slip cycle was
    resolved as a snap, e/R = 0.128 crashed with a None tangent.)"""
    tol = 1e-8
    r = run(sc(110, {"support": "friction", "mu": 0.4}, [0, 0.4], offset=offset))
    assert r.status == 0, r.message
    assert max(r.points["residual"]) <= tol
    snaps = [e for e in r.events if e["kind"] == "snap"]
    assert len(snaps) == snaps_expected
    assert all(s["force_drop"] > 0.3 * s["P_before"] for s in snaps)
    assert snaps[-1]["ends_slipping"] == ["left", "right"]
    if snaps_expected == 2:
        assert snaps[0]["ends_slipping"] == ["left"]
        land = [row for row in r.points.rows if row.get("landing")][0]
        assert land["state_left"] == "slip_out" and land["state_right"] == "stuck"
        assert land["fx_left"] == pytest.approx(-0.4 * land["fy_left"], abs=tol * 10)
        assert abs(land["fx_right"]) < 0.4 * land["fy_right"]
        assert snaps[1]["dy_snap"] > snaps[0]["dy_snap"]


def test_off_centre_free_indenter_unfolds_with_the_far_end_slipping_alone():
    """Phi = 80 deg, mu = 0.4 (the unfolding phase), a free indenter slightly off
    centre. Q = 0, so both ends carry the same horizontal force; the far end, the
    less loaded one, is the one at its friction limit, and the near end sticks
    inside its cone. (Both slipping has no regular path: status -4, what the
    one-end-at-a-time rule gave at the start when the near end came first in
    the order of the ends, for a load left of centre.)

    Independent checks: the mirror image (offset -e) is the same run with left
    and right exchanged; and the state is the centred unfolding one up to a rigid
    sideways translation (nothing holds the arch horizontally but the near end),
    so as e -> 0 its start stiffness tends to the linear theory's K_+(mu) and the
    far end slides twice the centred dx, both to within O(e)."""
    phi, mu = 80.0, 0.4
    assert linear.phase(math.radians(phi), mu) == "unfolding"
    ends = {"support": "friction", "mu": mu}
    path = [0.0, 0.2]
    centred = run(sc(phi, ends, path, indenter="free"))
    k_plus = float(linear.K_plus(math.radians(phi), mu))
    dev = {}
    for e in (0.02, 0.01):
        right = run(sc(phi, ends, path, indenter="free", offset=e))
        left = run(sc(phi, ends, path, indenter="free", offset=-e))
        for r, near, far in ((right, "right", "left"), (left, "left", "right")):
            assert r.status == 0, r.message
            slips = [(ev["end"], ev["direction"]) for ev in r.events
                     if ev["kind"] == "stick_to_slip"]
            assert slips == [(far, "slip_out")]
            assert np.all(np.abs(r.points[f"dx_{near}"]) <= 10 * TOL)
            fx, fy_near = np.abs(r.points[f"fx_{near}"]), r.points[f"fy_{near}"]
            assert np.all(fx[1:] < mu * fy_near[1:])            # the near end inside its cone
            assert np.all(np.diff(r.points[f"dx_{far}"]) > -10 * TOL)  # the far one slides out
            assert r.summary()["max_residual"] <= TOL
        np.testing.assert_allclose(left.points["P"], right.points["P"], rtol=100 * TOL, atol=1e-12)
        np.testing.assert_allclose(left.points["dx_right"], right.points["dx_left"],
                                   rtol=100 * TOL, atol=1e-12)
        dev[e] = (abs(right.points["stiffness"][0] / k_plus - 1.0),
                  abs(right.points["dx_left"][-1] / (2 * centred.points["dx"][-1]) - 1.0),
                  abs(right.points["P"][-1] / centred.points["P"][-1] - 1.0))
    for k in (0, 2):        # O(e): halving e about halves the deviation, and it is small
        assert dev[0.01][k] < 0.02
        assert 1.5 < dev[0.02][k] / dev[0.01][k] < 2.5, dev
    assert dev[0.01][1] < dev[0.02][1] < 1e-3, dev     # the slide: smaller, converging


def test_where_no_mode_set_obeys_friction_the_snap_says_its_path_is_the_fallback():
    """e/R = 0.128: the near end reaches |Fx/Fy| = mu while the far end slips.
    Enumerated here from the model's own tangents: none of the four mode pairs,
    in either direction along its path, keeps a slipping end moving the way it
    slips and a stuck end inside its cone. The rate problem has no solution:
    only dynamics can say how the arch leaves this point. The landing is an
    admissible equilibrium, but the jump's route is the fallback's, and the
    snap event says so (path_obeys_friction = False); the first snap's route
    does obey friction."""
    from elastica_bvp.numerics.continuation import tangent
    mu = 0.4
    r = run(sc(110, {"support": "friction", "mu": mu}, [0, 0.4], offset=0.128))
    snaps = [e for e in r.events if e["kind"] == "snap"]
    assert [s["path_obeys_friction"] for s in snaps] == [True, False]
    i = [k for k, row in enumerate(r.points.rows) if row.get("landing")][1] - 1
    m, u = r._states[i]
    assert m.modes == {"left": "slip_out", "right": "stuck"}
    obs = m.observe(u)
    assert abs(obs["fx_right"]) == pytest.approx(mu * obs["fy_right"], abs=1e-6)
    admissible = []
    for left in ("slip_out", "stuck"):
        for right in ("slip_out", "stuck"):
            p = m.with_modes({"left": left, "right": right}, {"left": obs["dx_left"]})
            t = tangent(p, u, np.eye(len(u))[-1] / p.scale) * p.scale
            g = {k: float(p.gradient(u, k) @ t) for k in
                 ("dx_left", "dx_right", "fx_left", "fy_left", "fx_right", "fy_right")}
            for sgn in (1, -1):
                ok = True
                for end, mode in (("left", left), ("right", right)):
                    if mode == "slip_out":
                        ok &= sgn * g[f"dx_{end}"] >= 0
                    else:   # on the cone's outer edge, the margin mu fy + fx must grow
                        ok &= sgn * (mu * g[f"fy_{end}"] + g[f"fx_{end}"]) >= 0
                admissible.append(ok)
    assert not any(admissible)


@pytest.mark.parametrize("indenter", ["held", "free"])
def test_off_centre_at_the_texts_mu_02_has_no_snap(indenter):
    """The paper's text gives mu = 0.2 for the off-centre run of Fig. 5d, its
    caption 0.4. At 110 deg, mu = 0.2 is in the unfolding phase (linear theory):
    an end slips from the first touch and no snap comes, under either indenter.
    So only the caption's 0.4 can show snaps."""
    assert linear.phase(math.radians(110), 0.2) == "unfolding"
    r = run(sc(110, {"support": "friction", "mu": 0.2}, [0, 0.6], offset=0.077,
               indenter=indenter))
    assert r.status == 0, r.message
    assert max(r.points["residual"]) <= TOL
    assert not [e for e in r.events if e["kind"] in ("snap", "fold")]
    first = [e for e in r.events if e["kind"] == "stick_to_slip"]
    assert first and first[0]["dy"] == 0.0
    assert np.all(np.diff(r.points["dy"]) > 0)


def test_push_and_release_mu02_closes_with_the_linear_backward_slope():
    phi, mu, dy0 = math.radians(110), 0.2, 1e-5
    r = run(sc(110, {"support": "friction", "mu": mu}, [0, 0.3, dy0, 0], tol=1e-10))
    assert r.status == 0, r.message
    kinds = [e["kind"] for e in r.events]
    assert kinds[:3] == ["stick_to_slip", "slip_to_stick", "stick_to_slip"]
    rev = r.events[1]
    assert rev["reason"] == "loading reversed" and rev["dy"] == pytest.approx(0.3, abs=1e-9)
    assert r.events[2]["direction"] == "slip_in"
    # the loop is closed: back at dy = 0 with no force and the ends home
    assert r.points["dy"][-1] == pytest.approx(0.0, abs=1e-12)
    assert abs(r.points["P"][-1]) < 1e-8 and abs(r.points["dx"][-1]) < 1e-8
    # the backward small-force slope is K_+(-mu) = K_-(mu) of the linear theory
    assert at(r, dy0) / dy0 == pytest.approx(float(linear.K_minus(phi, mu)), rel=1e-3)
    # hysteresis: on the way back the force is lower at the same dy
    fwd = run(sc(110, {"support": "friction", "mu": mu}, [0, 0.15], tol=1e-10))
    back = r.points["P"][(r.points["dy"] > 0.149) & (r.points["dy"] < 0.151)]
    assert back.size == 0 or np.all(back < fwd.points["P"][-1])


def test_push_and_release_mu04_reversible_before_the_snap_hysteretic_after():
    ends = {"support": "friction", "mu": 0.4}
    rev = run(sc(110, ends, [0, 0.1, 0.25, 0.1, 0]))
    assert rev.status == 0 and not [e for e in rev.events if e["kind"] == "stick_to_slip"]
    P = rev.points["P"][np.abs(rev.points["dy"] - 0.1) < 1e-9]
    assert len(P) == 2 and P[0] == pytest.approx(P[1], rel=10 * TOL)
    hyst = run(sc(110, ends, [0, 0.1, 0.45, 0.1]))
    assert any(e["kind"] == "snap" for e in hyst.events)
    P = hyst.points["P"][np.abs(hyst.points["dy"] - 0.1) < 1e-9]
    assert len(P) == 2 and P[1] < 0.7 * P[0]


def test_off_centre_free_indenter_cycles_back_to_rest_and_retrace():
    """e/R = 0.077, mu = 0.4, free indenter, two push-release cycles to dy = 0.3.
    The ends stay stuck (their anchors never move), so the response is elastic:
    the second push retraces the first, and each release ends at rest. On the
    way the left end's tangent grazes the substrate at dy ~ 0.24 (rolling_contact
    and at once unroll), on both pushes: a repeat, no dead end. (At rest the
    friction cone is a point; round-off crossing its edge there is no slip.)"""
    r = run(sc(110, {"support": "friction", "mu": 0.4}, [0, 0.3, 0, 0.3, 0], offset=0.077,
               indenter="free"))
    assert r.status == 0, r.message
    assert max(r.points["residual"]) <= TOL
    assert not [e for e in r.events if e["kind"] in ("stick_to_slip", "snap")]
    assert [e["kind"] for e in r.events] == ["rolling_contact", "unroll"] * 2
    P = r.points["P"][np.abs(r.points["dy"] - 0.3) < 1e-9]
    assert len(P) == 2 and P[1] == pytest.approx(P[0], rel=10 * TOL)
    rest = r.points.rows[-1]
    assert abs(rest["dy"]) < 1e-9 and abs(rest["P"]) < 1e-6
    assert abs(rest["dx_left"]) < 1e-12 and abs(rest["dx_right"]) < 1e-12


def test_off_centre_two_snap_cycles_repeat_from_the_stress_free_rest():
    """e/R = 0.128, mu = 0.4, held indenter, pushed past both snaps and released,
    twice. At P = 0 the ends carry fy = 0, so friction allows no fx, and the
    unilateral arch can only rest stress-free, with its ends home: each release
    ends there, and the second cycle repeats the first event for event."""
    r = run(sc(110, {"support": "friction", "mu": 0.4}, [0, 0.3, 0, 0.3, 0], offset=0.128))
    assert r.status == 0, r.message
    assert max(r.points["residual"]) <= TOL
    rest = [row for row in r.points.rows if abs(row["dy"]) < 1e-9][1:]
    assert len(rest) >= 2
    for row in rest:
        assert abs(row["P"]) < 1e-9
        assert abs(row["dx_left"]) < 1e-9 and abs(row["dx_right"]) < 1e-9
    ev = r.events
    turn = [k for k, e in enumerate(ev) if e.get("reason") == "loading reversed"
            and abs(e["dy"]) < 1e-9]
    first, second = ev[:turn[0]], ev[turn[-1] + 1:]
    assert [e["kind"] for e in first].count("snap") == 2
    assert [(e["kind"], e.get("end")) for e in second] == [(e["kind"], e.get("end")) for e in first]
    for a, b in zip(first, second):
        assert b["dy"] == pytest.approx(a["dy"], abs=10 * TOL)
        assert b["P"] == pytest.approx(a["P"], abs=10 * TOL * a["P"] + 1e-9)


def test_clamped_clamped_arch_half_full_and_collocation_agree():
    ends = {"support": "clamped"}
    path = [0, 0.1, 0.3]
    half = run(sc(110, ends, path, method="shooting"))
    full = run(sc(110, ends, path, model="full"))
    coll = run(sc(110, ends, path, method="collocation"))
    for r in (half, full, coll):
        assert r.status == 0, r.message
        assert set(r.points["state"]) == {"clamped"}
    for w in path[1:]:
        assert at(full, w) == pytest.approx(at(half, w), rel=10 * TOL)
        assert at(coll, w) == pytest.approx(at(half, w), rel=10 * TOL)
    # an added constraint (the clamp's angle) can only stiffen: more force than hinged
    hinged = run(sc(110, {"support": "pinned"}, path))
    for w in path[1:]:
        assert at(half, w) > at(hinged, w)
    # the clamp holds the end's tangent angle at its stress-free value, phi
    assert abs(half.points.rows[-1]["theta_end"] - math.radians(110)) < 1e-12


def test_full_arch_collocation_agrees_with_shooting_through_two_snaps():
    """The second method on the full arch: solve_bvp on both rods at once against
    closed-form shooting, on the off-centre scene with two snaps (e/R = Phi/15).
    P at every waypoint and every snap (where, from what, to what) agree to
    10 tol; each collocation row is a collocation row, its own re-check (the
    multiple-shooting defect over its mesh) within tol."""
    ends = {"support": "friction", "mu": 0.4}
    path = [0, 0.1, 0.15, 0.3, 0.45]
    off = math.radians(110) / 15
    sh = run(sc(110, ends, path, offset=off, method="shooting"))
    co = run(sc(110, ends, path, offset=off, method="collocation"))
    for r in (sh, co):
        assert r.status == 0, r.message
        assert r.model.startswith("full_arch")
    assert set(co.points["method"]) == {"collocation"} and max(co.points["residual"]) <= TOL
    for w in path[1:]:
        assert at(co, w) == pytest.approx(at(sh, w), rel=10 * TOL)
    s_sh, s_co = ([e for e in r.events if e["kind"] == "snap"] for r in (sh, co))
    assert len(s_sh) == len(s_co) == 2
    for a, b in zip(s_sh, s_co):
        assert b["dy_snap"] == pytest.approx(a["dy_snap"], abs=10 * TOL)
        for k in ("P_before", "P_after"):
            assert b[k] == pytest.approx(a[k], rel=10 * TOL)
        assert b["ends_slipping"] == a["ends_slipping"]
    assert any("one foot after a lift-off: not under" in e for e in co.effects["excluded"])


def test_a_collocation_run_that_sways_goes_on_by_collocation_on_the_full_arch():
    """The hinged arch under a free indenter, solver.method = "collocation": the
    half arch finds the sidesway point and hands over to the full arch, which is
    corrected by collocation too (seeded with the shooting shapes at the branch
    point), every row of the run a collocation row. It agrees with shooting at
    the branch point and far along the swayed branch, to 10 tol."""
    base = sc(110, {"support": "pinned"}, [0, 0.1, 0.2], indenter="free")
    sh = run(dict(base, solver={"tol": TOL, "method": "shooting"}))
    co = run(dict(base, solver={"tol": TOL, "method": "collocation"}))
    assert co.status == 0, co.message
    assert "full_arch from the branch point (dy = " in co.model
    assert set(co.points["method"]) == {"collocation"} and max(co.points["residual"]) <= TOL
    (b_sh,), (b_co,) = ([e for e in r.events if e["kind"] == "branch_point"] for r in (sh, co))
    assert b_co["dy"] == pytest.approx(b_sh["dy"], abs=10 * TOL)
    assert b_co["P"] == pytest.approx(b_sh["P"], rel=10 * TOL)
    for w in (0.1, 0.2):
        assert at(co, w) == pytest.approx(at(sh, w), rel=10 * TOL)
        assert at(co, w, "x_p") == pytest.approx(at(sh, w, "x_p"), abs=10 * TOL)
    assert abs(at(co, 0.2, "x_p")) > 0.1                 # swayed


def test_full_arch_collocation_stops_where_an_end_would_roll():
    """Under a free indenter the paper's off-centre arch sways until its far end's
    tangent reaches the substrate (dy = 0.240). Shooting rolls it; collocation,
    whose conditions hold the tip, stops there, at the same point, and says so
    in its effects."""
    base = sc(110, {"support": "friction", "mu": 0.4}, [0, 0.3], offset=0.077, indenter="free")
    sh = run(dict(base, solver={"tol": TOL, "method": "shooting"}))
    co = run(dict(base, solver={"tol": TOL, "method": "collocation"}))
    (roll,) = [e for e in sh.events if e["kind"] == "rolling_contact"]
    assert co.status == 2 and co.events[-1]["kind"] == "substrate_contact"
    assert co.events[-1]["dy"] == pytest.approx(roll["dy"], abs=10 * TOL)
    assert any(e.startswith("rolling contact: not under") for e in co.effects["excluded"])
    assert not any(e.startswith("rolling contact") for e in co.effects["included"])


def test_a_collocated_run_holds_a_rod_on_the_substrate_by_shooting_on_either_model():
    """A 172.9 deg clamped arch (a random sweep's scene) pushed to dy = 0.508: at
    0.395 the rods beside the clamps touch the substrate, a geometry only
    shooting holds. Collocated on the half arch the run went on from the touch by
    shooting; on the full arch asked for it stopped there (status 2), and its
    effects said that both did. Now both go on by shooting and say so.
    Independent checks: the touch and the last point are the shooting run's (to
    10 tol), and the half and the full arch agree."""
    tol = 1e-6
    scene = sc(172.86468826176883, {"support": "clamped"}, [0.0, 0.5082752350614255])
    sh = run(dict(scene, solver={"tol": tol, "method": "shooting"}))
    assert sh.status == 0 and sh.events[0]["ends"] == "rod on substrate"
    for model in ("auto", "full"):
        co = run(dict(scene, solver={"tol": tol, "method": "collocation", "model": model}))
        assert co.status == 0, co.message
        assert [(e["kind"], e.get("ends")) for e in co.events] == \
            [(e["kind"], e.get("ends")) for e in sh.events]
        assert co.events[0]["dy"] == pytest.approx(sh.events[0]["dy"], abs=10 * tol)
        assert co.points["P"][-1] == pytest.approx(sh.points["P"][-1], rel=10 * tol)
        assert co.points["method"][0] == "collocation" and co.points["method"][-1] == "shooting"
        assert any(e.startswith("rod on substrate:") and "by shooting from the touch" in e
                   for e in co.effects["included"])
        assert not any(e.startswith("rod on substrate") for e in co.effects["excluded"])


def test_clamped_hinged_deep_arch_limit_point_and_snap_back():
    """DaDeppo & Schmidt's 215-degree clamped-hinged circular arch under a crown
    dead load: limit load P R^2/EI = 8.97 (R = L/Phi), followed through it and
    through the snap-back in dy beyond it by arclength continuation."""
    phi_deg = 107.5
    r = run(sc(phi_deg, {"left": {"support": "clamped"}, "right": {"support": "pinned"}},
               [0, 0.66], indenter="free", protocol="arclength",
               contact={"substrate": False}))
    assert r.status == 0, r.message
    lp = [e for e in r.events if e["kind"] == "limit_point"][0]
    assert lp["P"] / math.radians(phi_deg) ** 2 == pytest.approx(8.97, abs=0.01)
    folds = [e for e in r.events if e["kind"] == "fold"]
    assert len(folds) == 2                                  # dy turns back, then forward
    assert folds[0]["dy"] > folds[1]["dy"] and folds[0]["dy"] > lp["dy"]
    assert not [e for e in r.events if e["kind"] == "snap"]  # followed, not jumped
    assert np.any(np.diff(r.points["dy"]) < 0)


def test_clamped_hinged_deep_arch_by_collocation():
    """The same benchmark by the second method, solve_bvp on the full arch: the
    published limit load, and shooting's limit point and folds to 10 tol."""
    phi_deg = 107.5
    kw = dict(indenter="free", protocol="arclength", contact={"substrate": False})
    ends = {"left": {"support": "clamped"}, "right": {"support": "pinned"}}
    sh = run(sc(phi_deg, ends, [0, 0.66], method="shooting", **kw))
    co = run(sc(phi_deg, ends, [0, 0.66], method="collocation", **kw))
    assert co.status == 0, co.message
    assert set(co.points["method"]) == {"collocation"} and max(co.points["residual"]) <= TOL
    lp = [e for e in co.events if e["kind"] == "limit_point"][0]
    assert lp["P"] / math.radians(phi_deg) ** 2 == pytest.approx(8.97, abs=0.01)
    marks = [(e["kind"], e["dy"], e["P"]) for e in sh.events]
    assert [m[0] for m in marks] == [e["kind"] for e in co.events]
    for (_, dy, P), e in zip(marks, co.events):
        assert e["dy"] == pytest.approx(dy, abs=10 * TOL)
        assert e["P"] == pytest.approx(P, abs=10 * TOL * max(1.0, abs(P)))


def test_unloading_a_sidesway_branch_rejoins_the_symmetric_branch():
    """Pinned ends, free indenter, pushed past the sidesway point and released
    below it. The asymmetric branch, followed back, folds in dy at its branch point
    (a pitchfork); the path must carry on along the symmetric branch through that
    point (it used to snap onto the mirror image and stall there). Independent
    check: the symmetric branch is also what a held indenter follows, so below the
    branch point both runs give the same P at the same dy."""
    ends = {"support": "pinned"}
    path = [0, 0.2, 0.05]
    free = run(sc(110, ends, path, indenter="free"))
    assert free.status == 0, free.message
    bps = [e for e in free.events if e["kind"] == "branch_point"]
    assert [b["followed"] for b in bps] == ["bifurcating", "symmetric"]
    assert bps[1].get("rejoined") and not [e for e in free.events if e["kind"] == "snap"]
    assert bps[1]["dy"] == pytest.approx(bps[0]["dy"], abs=math.sqrt(1e-2 * TOL))
    held = run(sc(110, ends, path, indenter="held"))
    fs = 0.1 * float(linear.K_pin(math.radians(110)))
    assert abs(at(free, 0.05) - at(held, 0.05)) <= 10 * TOL * max(fs, at(held, 0.05))
    assert abs(at(free, 0.05, "x_p")) <= 10 * TOL        # symmetric again
    # the unloading half of the asymmetric branch is the loading half: same point at 0.2
    i = int(np.argmin(np.abs(free.points["dy"] - 0.2)))
    assert abs(free.points["x_p"][i]) > 0.05


def test_no_branch_jump_near_an_imperfect_sidesway_point():
    """Off-centre (e/R = 0.077) at mu = 0.37: the far end slips from the start and
    the path passes close to a sidesway point (the scaled J's smallest singular
    value dips to 1e-3 of its largest near dy = 0.045). A long step once landed on
    the nearby, nearly parallel branch; the bordered determinant's sign change
    read as a branch point, and switching from it stalled (-1). The neck guard
    (a step over which the determinant changes sign is halved) now keeps the
    path on its branch before the jump's own check is reached (that check is
    asked directly, below). Independent check: the same scene with waypoints
    every 0.002 in dy (steps too short to jump) gives the same P at the common
    waypoints, and neither reports a branch point."""
    ends = {"support": "friction", "mu": 0.37}
    r = run(sc(110, ends, [0, 0.1, 0.2], offset=0.077))
    assert r.status == 0, r.message
    assert not [e for e in r.events if e["kind"] == "branch_point"]
    assert max(r.points["residual"]) <= TOL
    dense = run(sc(110, ends, list(np.round(np.arange(0, 0.2001, 0.002), 6)), offset=0.077))
    assert dense.status == 0 and not [e for e in dense.events if e["kind"] == "branch_point"]
    for w in (0.1, 0.2):
        assert at(r, w) == pytest.approx(at(dense, w), rel=10 * TOL)


def test_a_located_branch_point_whose_jacobian_is_regular_is_a_jump_taken_back():
    """The branch-jump check (BranchRules._jumped), asked of the driver directly, as
    no scene of the tests reaches it past the neck guard: at the hinged arch's
    sidesway point on the full arch (free indenter) the scaled J is singular
    (smallest singular value 8e-10 of its largest): a true branch point, kept. At
    a regular state of the same run (2e-2) a located sign change is a jump: the
    row of the step is dropped and the engine steps back from where it was, a
    quarter of the step's length; after JUMP_RETRIES of them the point is kept."""
    from elastica_bvp.branch_rules import JUMP_RETRIES
    from elastica_bvp.protocol import Driver
    r = run(sc(110, {"support": "pinned"}, [0, 0.1], indenter="free", model="full",
               follow="symmetric"))
    bp = next(e for e in r.events if e["kind"] == "branch_point")
    i = int(np.argmin(np.abs(np.array(r.points["dy"]) - bp["dy"])))
    (p, u), (q, v) = r._states[i], r._states[2]
    assert r.points["dy"][i] == pytest.approx(bp["dy"], abs=1e-12)

    class Engine:
        def __init__(self):
            self.back = []

        def retreat(self, point, length):
            self.back.append((point, length))

    class Step:
        arclength = 0.8

    drv = Driver(q, [0.0, 0.1], TOL)
    drv._record(q, v)
    eng, before = Engine(), object()
    assert not drv._jumped(p, u, eng, before, Step) and not eng.back
    n = len(drv.points)
    assert drv._jumped(q, v, eng, before, Step)
    assert len(drv.points) == n - 1 and eng.back == [(before, 0.2)]
    for _ in range(JUMP_RETRIES - 1):
        drv._record(q, v)
        assert drv._jumped(q, v, eng, before, Step)
    assert not drv._jumped(q, v, eng, before, Step) and len(eng.back) == JUMP_RETRIES


@pytest.mark.parametrize("tol", [1e-6, 1e-8])
@pytest.mark.parametrize("phi,support,path", [
    (166.84497568345142, "clamped", [0.0, 0.20388445180072018, 0.028167963702097443]),
    (42.38205657451604, "pinned", [0.0, 0.11377956920069937, 0.029105067716265726]),
    (6.70269468908754, "pinned", [0.0, 0.04710492373419813, 0.0030658227907550614]),
])
def test_a_released_sidesway_rejoins_whichever_of_its_events_is_found_first(
        phi, support, path, tol):
    """Two scenes of the random sweeps, free indenter, pushed past the sidesway
    point and released below it. Back at its branch point the asymmetric branch
    folds in dy as the full arch's bordered determinant changes sign, and the
    step decides which of the two is located first. Found as a branch point, it
    was read as a new one: the run switched onto the sidesway branch again, as a
    subcritical one, and its snap's search ran into the substrate (status 2; at
    tol 1e-6 for the clamped arch, at 1e-8 for the pinned one). Either way it is
    now the rejoin. P is stationary there too (the branch is even in the sway's
    amplitude): a 6.7 deg arch (tolerance sweep, seed 152) found that first at
    tol 1e-6, and the step from it went on down the symmetric branch, where
    neither the fold nor the determinant changes sign, with no rejoin said and
    on the full arch; it is the rejoin too. Independent check: a held indenter
    follows the symmetric branch, and at the release's end both give the same
    P."""
    def scene(indenter):
        return {"arch": {"phi_deg": phi}, "ends": {"support": support},
                "load": {"path": path, "indenter": indenter}, "solver": {"tol": tol}}
    free, held = run(scene("free")), run(scene("held"))
    assert free.status == held.status == 0, free.message
    bps = [e for e in free.events if e["kind"] == "branch_point"]
    assert [b["followed"] for b in bps] == ["bifurcating", "symmetric"] and bps[1]["rejoined"]
    assert not [e for e in free.events if e["kind"] == "snap"]
    a, b = free.points.rows[-1], held.points.rows[-1]
    # the waypoint is located to tol in arclength: compare at the same dy, along
    # the held run's slope there
    P_held = b["P"] + b["stiffness"] * (a["dy"] - b["dy"])
    assert abs(a["dy"] - b["dy"]) <= 10 * tol
    fs = 0.1 * float(linear.K_pin(math.radians(phi)))
    assert abs(a["P"] - P_held) <= 10 * tol * max(fs, b["P"])
    assert abs(a["x_p"]) <= 10 * tol


HINGE_AND_STUCK = {"arch": {"phi_deg": 158.52540832879114},
                   "ends": {"left": {"support": "pinned"},
                            "right": {"support": "friction", "mu": 0.3}},
                   "load": {"path": [0.0, 0.4432032045602051, 0.005115610827328424],
                            "indenter": "free"}}


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_hinge_and_a_stuck_friction_end_sway_and_rejoin_as_two_hinges(tol):
    """A 158.5 deg arch, hinged on the left and on friction on the right (mu =
    0.3, free indenter; tolerance sweep, seed 313), pushed to 0.443 and released.
    Its friction end never slips: stuck, it is a hinge, and the arch sways and
    comes back as a hinged arch does. Back at the branch point the sway folds
    in dy and P is stationary (the branch is even in the sway's amplitude); the
    scene's supports differ, so this was not taken for the sway's return. At tol
    1e-9 the fold, 1e-12 in dy from the branch point, was located first and
    taken for a snap, whose search lifted the friction end (-2). The ends alike
    in their modes now make the scene's symmetric states mirror images
    (``FullArch.mirror_alike``), and the return is the rejoin, its branch point
    located on the full arch's symmetric states (``state_det``).

    Independent check: the hinged-hinged arch of the same angle, on the half arch
    and its antisymmetric determinant. Its branch point is where the push sways
    and where the release rejoins (10 tol), and its symmetric branch carries the
    release's last point (10 tol, along its slope)."""
    r = run({**HINGE_AND_STUCK, "solver": {"tol": tol}})
    assert r.status == 0, r.message
    assert not [e for e in r.events if e["kind"] in ("stick_to_slip", "snap", "fold")]
    assert max(np.abs(r.points["dx_right"])) <= 10 * tol
    bps = [e for e in r.events if e["kind"] == "branch_point"]
    assert [(b["followed"], b["symmetry"]) for b in bps] == [
        ("bifurcating", "antisymmetric"), ("symmetric", "antisymmetric")]
    assert bps[1]["rejoined"]
    hinged = {"arch": HINGE_AND_STUCK["arch"], "ends": {"support": "pinned"},
              "load": {"indenter": "free"}, "solver": {"tol": tol, "follow": "symmetric"}}
    ref = run({**hinged, "load": {**hinged["load"], "path": [0.0, 0.02]}})
    assert ref.model.startswith("half_arch")
    (h,) = [e for e in ref.events if e["kind"] == "branch_point"]
    for b in bps:
        assert b["dy"] == pytest.approx(h["dy"], abs=10 * tol)
        assert b["P"] == pytest.approx(h["P"], abs=10 * tol * h["P"])
    end = run({**hinged, "load": {**hinged["load"], "path": [0.0, HINGE_AND_STUCK["load"]["path"][-1]]}})
    a, b = r.points.rows[-1], end.points.rows[-1]
    assert abs(a["dy"] - b["dy"]) <= 10 * tol
    assert abs(a["P"] - (b["P"] + b["stiffness"] * (a["dy"] - b["dy"]))) <= 10 * tol * b["P"]
    assert abs(a["x_p"]) <= 10 * tol


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_two_stuck_friction_ends_of_unlike_mu_sway_where_two_hinges_do(tol):
    """The 158.5 deg arch of the test above on two friction ends, mu = 0.5 on the
    left and 0.3 on the right, centred under a free indenter and kept on its
    symmetric branch. Both ends stay stuck (each is a hinge until it slips or
    lifts, and each of those is its own event), so the states are mirror images
    though the supports differ (``FullArch.mirror_alike``), and the branch point
    is the sway's, antisymmetric (it said "none"). Independent check: the
    hinged-hinged arch on the half arch, whose antisymmetric determinant gives
    the branch point: the same dy and P, to 10 tol."""
    scene = {"arch": HINGE_AND_STUCK["arch"],
             "ends": {"left": {"support": "friction", "mu": 0.5},
                      "right": {"support": "friction", "mu": 0.3}},
             "load": {"path": [0.0, 0.02], "indenter": "free"},
             "solver": {"tol": tol, "follow": "symmetric"}}
    r = run(scene)
    assert r.status == 0, r.message
    assert r.model.startswith("full_arch")
    (b,) = r.events
    assert (b["kind"], b["symmetry"], b["followed"]) == ("branch_point", "antisymmetric", "symmetric")
    ref = run({**scene, "ends": {"support": "pinned"}})
    assert ref.model.startswith("half_arch")
    (h,) = [e for e in ref.events if e["kind"] == "branch_point"]
    assert b["dy"] == pytest.approx(h["dy"], abs=10 * tol)
    assert b["P"] == pytest.approx(h["P"], abs=10 * tol * h["P"])
    assert max(np.abs(r.points["dx_left"]) + np.abs(r.points["dx_right"])) <= 10 * tol


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_rejoin_that_steps_past_the_waypoint_comes_back_to_it(tol):
    """A 164.8 deg hinged arch under a free indenter (deep hinged tolerance sweep,
    seed 364), pushed to 0.347 and released to 0.0046575, 7.5e-6 in dy below its
    first branch point (0.004665). The release's sway rejoins the symmetric
    branch there, and the step off the branch point (the third of
    BRANCH_OFFSETS at tol 1e-9, where Newton failed nearer) landed 8.1e-5 past
    the waypoint. The leg restarted past its waypoint never met it: the path
    went on down, through dy = 0 into tension (P = -276 at dy = -0.27), and
    stalled after 60 s. The waypoint's own state on that branch now takes the
    step's place.

    Independent check: the symmetric branch pushed from rest to the waypoint (the
    hinged arch on the half arch, kept symmetric) has the same P there, to
    10 tol; and no point of the release passes the waypoint."""
    scene = {"arch": {"phi_deg": 164.8443632105678}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.34749237996806087, 0.004657490678602673],
                      "indenter": "free"}, "solver": {"tol": tol}}
    target = scene["load"]["path"][-1]
    r = run(scene)
    assert r.status == 0, r.message
    rejoin = r.events[-1]
    assert rejoin["kind"] == "branch_point" and rejoin["followed"] == "symmetric"
    assert 0 < rejoin["dy"] - target < 1e-5
    dy = np.asarray(r.points["dy"])
    top = int(np.argmax(dy))
    assert dy[top:].min() >= target - 1e-12 and dy[-1] == pytest.approx(target, abs=1e-12)
    ref = run({**scene, "load": {"path": [0.0, target], "indenter": "free"},
               "solver": {"tol": tol, "follow": "symmetric"}})
    assert ref.status == 0 and ref.model.startswith("half_arch")
    assert r.points["P"][-1] == pytest.approx(ref.points["P"][-1], rel=10 * tol)
    assert abs(r.points["x_p"][-1]) <= 10 * tol


@pytest.mark.parametrize("phi, ends, k_twin", [
    (100.0, {"left": {"support": "spring", "k": 2.0}, "right": {"support": "spring", "k": 8.0}}, 3.2),
    (60.0, {"left": {"support": "pinned"}, "right": {"support": "spring", "k": 3.0}}, 6.0),
])
@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_unlike_sliding_ends_under_a_free_indenter_are_their_symmetric_twin(phi, ends, k_twin, tol):
    """A free indenter holds nothing sideways, so both ends carry the same thrust
    H and only their series compliance enters the shape's problem: ends on
    springs k_l and k_r (a hinge is k = inf) are the symmetric arch on two
    springs of k = 2 / (1/k_l + 1/k_r), slid sideways. Independent check: that
    twin on the half arch. The full arch with its unlike ends has the twin's P,
    its span opens by twice the twin's end slide (each dx outward), and its load
    point stands midway between its ends."""
    path = {"path": [0.0, 0.3 if phi > 90 else 0.2], "indenter": "free"}
    r = run({"arch": {"phi_deg": phi}, "ends": ends, "load": path, "solver": {"tol": tol}})
    twin = run({"arch": {"phi_deg": phi}, "ends": {"support": "spring", "k": k_twin},
                "load": path, "solver": {"tol": tol, "follow": "symmetric"}})
    assert r.status == twin.status == 0, (r.message, twin.message)
    assert r.model.startswith("full_arch") and twin.model.startswith("half_arch")
    assert not r.events and not twin.events
    P, dl, dr, xp = (r.points[k][-1] for k in ("P", "dx_left", "dx_right", "x_p"))
    assert P == pytest.approx(twin.points["P"][-1], rel=10 * tol)
    assert dl + dr == pytest.approx(2 * twin.points["dx_right"][-1], abs=10 * tol)
    assert xp == pytest.approx(0.5 * (dr - dl), abs=10 * tol)
    if ends["left"]["support"] == "spring":          # the same thrust on both springs
        assert dl * ends["left"]["k"] == pytest.approx(dr * ends["right"]["k"], rel=10 * tol)
    else:
        assert dl == pytest.approx(0.0, abs=10 * tol)


HINGE_AND_SPRING = {"arch": {"phi_deg": 154.17958031156087},
                    "ends": {"left": {"support": "pinned"},
                             "right": {"support": "spring", "k": 5.0}},
                    "load": {"path": [0.0, 0.26700207503393153, 0.009196627324432572],
                             "indenter": "free"}}


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_hinge_and_spring_sway_rejoins_the_branch_it_left(tol):
    """A 154.2 deg arch, hinged on the left and on a spring (k = 5) on the right,
    centred under a free indenter (deep hinged tolerance sweep, seed 384), pushed
    to 0.267 and released to 0.0092. The free indenter holds nothing sideways, so
    only the ends' series compliance enters the shape's problem: it is that of
    two springs of k = 10, up to a rigid slide. The scene has no mirror image of
    its own, and still a pitchfork. The push sways there, and the release comes
    back to the point, where the sway folds in dy. At tol 1e-6 that fold was
    located before the determinant's root, and the arch snapped from it to a
    lift-off (-2); at 1e-9 the root came first, and the step off it went the
    way its mirror key pointed, which happened to be the release's. Now the
    return is a rejoin at both tols, oriented by the release.

    Independent check: the symmetric scene of two springs of k = 10 (on the half
    arch, kept symmetric). Its antisymmetric determinant's branch point is the
    push's and the return's in dy, to 10 tol or within the bracket an event
    reports; pushed from rest to each event's dy, and to the waypoint, it has
    the same P, to 10 tol. (P is checked at the event's own dy: near the point
    the arch's stiffness is 108, so a location good to tol in dy moves P by 100
    times that.)"""
    r = run({**HINGE_AND_SPRING, "solver": {"tol": tol}})
    assert r.status == 0, r.message
    kinds = [e["kind"] for e in r.events]
    assert "fold" not in kinds and "snap" not in kinds
    b = [e for e in r.events if e["kind"] == "branch_point"]
    assert [(e["followed"], e.get("rejoined", False)) for e in b] == \
        [("bifurcating", False), ("original", True)]
    twin = {"arch": HINGE_AND_SPRING["arch"], "ends": {"support": "spring", "k": 10.0}}
    ref = run({**twin, "load": {"path": [0.0, 0.02], "indenter": "free"},
               "solver": {"tol": tol, "follow": "symmetric"}})
    assert ref.model.startswith("half_arch")
    (h,) = [e for e in ref.events if e["kind"] == "branch_point"]

    def twin_P(dy):
        rest = run({**twin, "load": {"path": [0.0, dy], "indenter": "free"},
                    "solver": {"tol": tol, "follow": "symmetric"}})
        assert rest.status == 0 and rest.points["dy"][-1] == pytest.approx(dy, abs=1e-12)
        return rest.points["P"][-1]

    for e in b:
        # where Newton failed next to the point (a tight tol, J singular on the
        # full arch) the event says how closely it was located
        box = e.get("located_within", {"dy": [e["dy"]] * 2})["dy"]
        assert box[0] - 10 * tol <= h["dy"] <= box[1] + 10 * tol
        assert e["P"] == pytest.approx(twin_P(e["dy"]), rel=10 * tol)
    target = HINGE_AND_SPRING["load"]["path"][-1]
    assert r.points["dy"][-1] == pytest.approx(target, abs=1e-12)
    assert r.points["P"][-1] == pytest.approx(twin_P(target), rel=10 * tol)


SWAY_PAIR = {"arch": {"phi_deg": 135.8268889931665}, "ends": {"support": "clamped"},
             "load": {"path": [0.0, 0.5267636232605818, 0.05202717440743053],
                      "indenter": "free"}}


def _run_at(scene, tol):
    return run({**scene, "solver": {"tol": tol}})


def _held_to(scene, dy, tol):
    """The scene under a held indenter (which follows the symmetric branch), pushed
    to dy."""
    return run({**scene, "load": {"path": [0.0, dy], "indenter": "held"}, "solver": {"tol": tol}})


def test_a_sway_between_two_branch_points_is_the_same_at_every_tol():
    """A clamped 135.8 deg arch under a free indenter (a random sweep's scene, run
    at two tolerances): it sways at dy = 0.378 and the sway rejoins the symmetric
    branch at 0.4727, a second branch point; pushed to 0.527 and released, the
    path sways again at 0.4727 and rejoins at 0.378. At tol 1e-9 the release's
    branch point was located 3.6e-5 off on the full arch (its symmetric branch's
    J is singular there, and Newton cannot reach a tight tol near it); the sway's
    return to 0.378 was read as a limit point, the fold there was lost, and the
    path went round the mirror image against the release, with a snap of zero
    force drop. At 1e-6 the return to 0.4727 was read as a limit point.

    Independent checks: the branch point at 0.4727 is found twice, by two
    methods (on the push as the sway's fold back to the symmetric states, on the
    full arch; on the release as a root of the half arch's antisymmetric
    determinant), and both agree to tol; so does the one at 0.378 (the half
    arch's root on the push, the sway's return on the release). The two
    tolerances give the same events, at the same points to the looser tol, and
    the release never moves against its loading."""
    loose, tight = _run_at(SWAY_PAIR, 1e-6), _run_at(SWAY_PAIR, 1e-9)
    for r in (loose, tight):
        assert r.status == 0, r.message
        kinds = [(e["kind"], e.get("followed")) for e in r.events]
        assert kinds == [("branch_point", "bifurcating"), ("limit_point", None),
                         ("branch_point", "symmetric"), ("branch_point", "bifurcating"),
                         ("limit_point", None), ("branch_point", "symmetric")]
        bp = [e for e in r.events if e["kind"] == "branch_point"]
        tol = r.summary()["solver"]["tol"]
        for a, b in ((bp[1], bp[2]), (bp[0], bp[3])):
            assert a["dy"] == pytest.approx(b["dy"], abs=10 * tol)
            assert a["P"] == pytest.approx(b["P"], abs=10 * tol * a["P"])
        # the limit points are the sway's own maximum of P, once each way
        lp = [e for e in r.events if e["kind"] == "limit_point"]
        assert lp[0]["P"] > bp[1]["P"] and lp[0]["dy"] < bp[1]["dy"] - 1e-3
        assert lp[1]["dy"] == pytest.approx(lp[0]["dy"], abs=10 * tol)
        dy = np.array(r.points["dy"])
        top = int(np.argmax(dy))
        assert np.all(np.diff(dy[top:]) <= 10 * tol)        # the release goes one way
        assert "half_arch again from dy = 0.472731" in r.model
    for a, b in zip(loose.events, tight.events):
        assert a["dy"] == pytest.approx(b["dy"], abs=10 * 1e-6)
        assert a["P"] == pytest.approx(b["P"], abs=10 * 1e-6 * b["P"])


def test_a_sway_that_falls_in_P_returns_to_its_branch_point_without_a_limit_point():
    """A shallow pinned arch (55.9 deg, a random sweep's scene) under a free
    indenter sways at dy = 0.1217 on a branch whose P falls as dy grows, and is
    released below it. The branch is even in the sway's amplitude, so at its
    return to the branch point both P and dy are stationary: at tol 1e-6 the
    rates' round-off turned that point into 16 limit points, over 25 rows that
    crawled onto the mirror image without moving. Independent check: a held
    indenter follows the symmetric branch, and below the branch point both give
    the same P."""
    ends, path = {"support": "pinned"}, [0.0, 0.24061614993807487, 0.05739906665460354]
    tol = 1e-6
    free = run(sc(55.88861627286361, ends, path, indenter="free", tol=tol))
    held = run(sc(55.88861627286361, ends, path, indenter="held", tol=tol))
    assert free.status == held.status == 0, free.message
    assert [(e["kind"], e.get("followed")) for e in free.events] == [
        ("branch_point", "bifurcating"), ("branch_point", "symmetric")]
    bp = free.events
    assert bp[1]["dy"] == pytest.approx(bp[0]["dy"], abs=10 * tol)
    # the release comes back along the same sway, not onto its mirror image
    sway = [q["fy_left"] - q["fy_right"] for q in free.points.rows if q["model"] == "full"]
    assert len({np.sign(v) for v in sway if abs(v) > 10 * tol * bp[0]["P"]}) == 1
    a, b = free.points.rows[-1], held.points.rows[-1]
    assert a["dy"] == pytest.approx(b["dy"], abs=10 * tol)
    assert a["P"] == pytest.approx(b["P"] + b["stiffness"] * (a["dy"] - b["dy"]),
                                   abs=10 * tol * b["P"])
    assert free.points.rows[-1]["model"] == "half"


def test_a_sway_back_at_its_branch_point_at_tol_1e_10_rejoins():
    """The clamped sway pair at tol 1e-10: Newton cannot reach that tol near the
    branch points on the full arch. Stepping off onto the sway used to fail there
    (-1); now the step goes further off (up to 1.6e-2 scaled) until it converges,
    and a stall of the sway right at its return is the rejoin. Independent check:
    the same branch points as at tol 1e-6, to that tol."""
    r, ref = _run_at(SWAY_PAIR, 1e-10), _run_at(SWAY_PAIR, 1e-6)
    assert r.status == 0, r.message
    bp = [(e["dy"], e["P"]) for e in r.events if e["kind"] == "branch_point"]
    bp_ref = [(e["dy"], e["P"]) for e in ref.events if e["kind"] == "branch_point"]
    assert len(bp) == len(bp_ref) == 4
    for (dy, P), (dy0, P0) in zip(bp, bp_ref):
        assert dy == pytest.approx(dy0, abs=1e-5) and P == pytest.approx(P0, rel=1e-5)


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_snap_whose_search_meets_a_branch_point_lands_on_the_symmetric_branch(tol):
    """A clamped 136.3 deg arch under a free indenter (a random sweep's scene)
    sways at dy = 0.360; the sway's P peaks and its dy folds at 0.5005, and the
    arch snaps there. The continued branch goes back down in dy to a second
    branch point of the symmetric branch (0.4939), past which the symmetric
    branch is stable again: the landing is on it, at the fold's dy. The search
    used to go on along the sway through that point into its mirror image, and
    round to the mirror of the fold: at tol 1e-6 it "landed" there, with no force
    drop (the same P), at 1e-9 it searched its whole length (-2).

    Independent check: a held indenter follows the symmetric branch; its P at the
    snap's dy is the landing's, and at the push's end the free indenter's."""
    scene = {"arch": {"phi_deg": 136.33407039479252}, "ends": {"support": "clamped"},
             "load": {"path": [0.0, 0.5621713287670489], "indenter": "free"}}
    r = _run_at(scene, tol)
    assert r.status == 0, r.message
    assert [(e["kind"], e.get("followed")) for e in r.events] == [
        ("branch_point", "bifurcating"), ("limit_point", None), ("fold", None),
        ("branch_point", "symmetric"), ("snap", None), ("limit_point", None)]
    fold, bp, snap = r.events[2], r.events[3], r.events[4]
    assert bp["rejoined"] and bp["during"] == "snap" and bp["dy"] < fold["dy"]
    assert snap["dy_snap"] == pytest.approx(fold["dy"], abs=10 * tol)
    assert snap["P_before"] == pytest.approx(fold["P"], abs=10 * tol * fold["P"])
    assert snap["force_drop"] > 0.5
    held = _held_to(scene, snap["dy_snap"], tol)
    assert held.status == 0 and not held.events
    assert snap["P_after"] == pytest.approx(held.points.rows[-1]["P"], abs=10 * tol * snap["P_after"])
    end = _run_at({**scene, "load": {**scene["load"], "indenter": "held"}}, tol).points.rows[-1]
    assert r.points.rows[-1]["P"] == pytest.approx(end["P"], abs=10 * tol * end["P"])
    assert r.points.rows[-1]["x_p"] == 0.0 and r.points.rows[-1]["model"] == "half"


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_sway_on_one_pressed_hinge_back_where_both_hinges_touch(tol):
    """Deep hinged arches under a free indenter (random sweeps' scenes) sway with
    one hinge pressed on the substrate; the sway comes back to the symmetric state
    where the other hinge touches too, both at theta = pi with no moment. There
    the one's release and the other's press coincide, and which was located first
    was round-off's choice, by tol: on a snap's search (147.6 deg) the release
    sent the search down the symmetric branch to P = 0 (-2 at tol 1e-9), the press
    on along the symmetric branch to a landing (tol 1e-6); on the path (176.8 deg)
    a release, a press and a press again at one point, or one press. Both now go
    on along the symmetric branch, both hinges pressed, the way the search or the
    loading goes. Independent check: the snap lands where a held indenter's run
    is (the symmetric branch), to tol."""
    def scene(phi, path):
        return {"arch": {"phi_deg": phi}, "ends": {"support": "pinned"},
                "load": {"path": path, "indenter": "free"}, "solver": {"tol": tol}}
    sc = scene(147.5935959612239, [0.0, 0.6429598095083672])
    r = run(sc)
    assert r.status == 0, r.message
    assert [(e["kind"], e.get("end")) for e in r.events] == [
        ("branch_point", None), ("end_pressed", "right"), ("lying_contact", "right"),
        ("limit_point", None), ("fold", None), ("lying_released", "right"),
        ("end_pressed", "left"), ("lying_contact", "left"), ("lying_contact", "right"),
        ("snap", None)]
    snap = r.events[-1]
    held = _held_to(sc, snap["dy_snap"], tol)
    assert held.status == 0 and held.points.rows[-1]["x_p"] == 0.0
    assert snap["P_after"] == pytest.approx(held.points.rows[-1]["P"], abs=10 * tol * snap["P_after"])
    r = run(scene(176.835395701432, [0.0, 0.24325562893489]))
    assert r.status == 0, r.message
    assert [(e["kind"], e.get("end")) for e in r.events][:3] == [
        ("branch_point", None), ("end_pressed", "right"), ("end_pressed", "left")]


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_sway_on_one_rolled_end_back_where_both_tips_come_down(tol):
    """A 147.3 deg arch on springs (k = 12.3; seed 111 of the tolerance sweep),
    pushed past its fold (both rolled contacts back at their tips) and released:
    it sways at dy = 0.344 and snaps. The search follows the sway, the left end
    rolled (the sway's mirror image the convention takes; the right end rolled
    before session 41), up to the symmetric state where the right tip comes down
    too (the push's fold): the left's unroll and the right's roll coincide there, and
    which was located first chose the route (at tol 1e-6 the unroll: down the
    push's unstable branch to the indented point on the substrate, status 2; at
    1e-9 the roll: a landing). Both ends now go on rolled, or both unrolled,
    whichever goes the search's way (rolled first, as pressed hinges are).
    Independent check: the snap lands where a fresh push to the same dy is, on
    the symmetric branch both rolled, to tol."""
    scene = {"arch": {"phi_deg": 147.30000312134516},
             "ends": {"support": "spring", "k": 12.348567748455071},
             "load": {"path": [0.0, 0.5242631351036712, 0.22270075665592928]}}
    r = _run_at(scene, tol)
    assert r.status == 0, r.message
    search = [(e["kind"], e.get("end")) for e in r.events if e.get("during") == "snap"]
    assert search[-2:] == [("rolling_contact", "left"), ("rolling_contact", "right")]
    snap = r.events[-1]
    assert snap["kind"] == "snap" and snap["force_drop"] < 0      # it lands higher
    # the landing is at the control the search left (the snap's dy; its start,
    # dy_snap, is one step off the branch point along the sway)
    fresh = run({**scene, "load": {"path": [0.0, snap["dy"]]}, "solver": {"tol": tol}})
    assert fresh.status == 0 and fresh.points.rows[-1]["x_p"] == 0.0
    assert snap["P_after"] == pytest.approx(fresh.points.rows[-1]["P"],
                                            abs=10 * tol * snap["P_after"])


RELEASED_UNSTABLE = {"arch": {"phi_deg": 167.10455491042094}, "ends": {"support": "pinned"},
                     "load": {"path": [0.0, 0.3179077412755096, 0.0024163863469313616],
                              "indenter": "free"}}


@pytest.mark.parametrize("tol, model", [(1e-6, "auto"), (1e-9, "auto"), (1e-6, "full")])
def test_a_release_onto_a_stretch_unstable_to_sidesway_goes_back_along_the_sway(tol, model):
    """A 167.1 deg hinged arch under a free indenter (seed 114 of the tolerance
    sweep), pushed past its snap and released nearly to rest. The push leaves the
    symmetric branch at its branch point (dy = 0.0034) for a sway with the right
    hinge pressed; the sway comes back to the symmetric state where the left hinge
    touches too (0.0805). The symmetric branch between, both hinges released, is
    the stretch the push left: unstable to the sway. On the release both hinges'
    moments return to zero together at 0.0805, and the path went down that
    unstable stretch (a silent wrong answer, then a snap at its branch point that
    came back to where it began, -2). Now the release goes back along the sway:
    a branch point at the hinges (the released branch's antisymmetric determinant
    has the sign opposite to the stress-free arch's), one hinge released there,
    the other where the push pressed it, the rejoin at the push's branch point.
    Independent checks: each of those is where the push had it (dy and P to tol),
    and states on the way down are a fresh push's to the same dy (P, |x_p|). The
    full arch asked for (where both hinges' release is the full arch's own rule,
    ContactRules._ends_symmetric) does the same."""
    r = run({**RELEASED_UNSTABLE, "solver": {"tol": tol, "model": model}})
    assert r.status == 0, r.message
    push = [e for e in r.events if not e.get("during")
            and e["dy"] <= 0.1 and r.events.index(e) < 3]
    bp, right, left = push          # branch point, right pressed, left pressed
    assert (bp["kind"], right["kind"], left["kind"]) == ("branch_point",) + ("end_pressed",) * 2
    snap = max(i for i, e in enumerate(r.events) if e["kind"] == "snap")
    back = [e for e in r.events[snap + 1:] if not e.get("during")]
    assert [(e["kind"], e.get("end"), e.get("at"), e.get("followed")) for e in back] == [
        ("branch_point", None, "hinges", "bifurcating"), ("end_released", "left", None, None),
        ("end_released", "right", None, None), ("branch_point", None, None, "symmetric")]
    assert back[-1].get("rejoined")
    for ours, theirs in zip(back[1:], (left, right, bp)):
        assert ours["dy"] == pytest.approx(theirs["dy"], abs=10 * tol)
        assert ours["P"] == pytest.approx(theirs["P"], abs=10 * tol * max(1.0, theirs["P"]))
    assert back[0]["dy"] == back[1]["dy"] and back[0]["P"] == back[1]["P"]
    rows = r.points.rows
    if model == "auto":
        # back on the half arch, the path passes through the rejoin's branch point
        # itself, not the point met along the sway (which can lie past it, on the
        # unstable symmetric stretch)
        assert [row["x_p"] for row in rows if row["dy"] == back[-1]["dy"]] == [0.0]
    start = next(i for i, row in enumerate(rows) if row["dy"] < back[0]["dy"]
                 and i > 0 and rows[i - 1]["dy"] >= back[0]["dy"] and row["x_p"] != 0.0)
    down = [row["dy"] for row in rows[start:]]
    assert all(b <= a for a, b in zip(down, down[1:]))      # no snap on the way down
    for lo, hi in ((right["dy"], left["dy"]), (bp["dy"], right["dy"])):
        row = next(row for row in rows[start:] if lo + 1e-3 < row["dy"] < hi - 1e-3)
        fresh = run({**RELEASED_UNSTABLE, "load": {**RELEASED_UNSTABLE["load"],
                                                   "path": [0.0, row["dy"]]},
                     "solver": {"tol": tol}}).points.rows[-1]
        assert fresh["dy"] == pytest.approx(row["dy"], abs=tol)       # the waypoint, to tol
        assert row["P"] == pytest.approx(fresh["P"], abs=10 * tol * max(1.0, fresh["P"]))
        assert abs(row["x_p"]) == pytest.approx(abs(fresh["x_p"]), abs=10 * tol)
    if model == "auto":
        assert rows[-1]["model"] == "half" and "half_arch again from dy = 0.00341" in r.model


@pytest.mark.parametrize("tol", [1e-6, 1e-8])
def test_a_release_that_unrolls_both_ends_onto_an_unstable_stretch_goes_along_the_sway(tol):
    """A 150.6 deg arch on springs (k = 5.2; seed 36 of the random scenes), pushed
    until its rolled tails touch and part again, and released nearly to rest. The
    push sways at dy = 0.0868 (the left end rolls on the sway) and comes back to
    the symmetric branch where the right tip comes down (0.1186). On the release
    both contacts come back to their tips there together; which unroll was
    located first chose the route: on along the sway (retracing the push), or,
    with both unrolled, down the symmetric stretch the push had left for the
    sway (unstable: its antisymmetric determinant has the sign opposite to the
    stress-free arch's), a snap at its branch point and a search that came back
    to its start (-2). Now a branch point at the tips, the sway: one contact
    unrolls there, the other where the push's sway rolled it, the rejoin at the
    push's branch point (the sway is the push's mirror image, the same P).
    Independent checks: those events where the push had them, to tol; states on
    the way down a fresh push's to the same dy (P, |x_p|)."""
    scene = {"arch": {"phi_deg": 150.55097192931004},
             "ends": {"support": "spring", "k": 5.212779738518789},
             "load": {"path": [0.0, 0.4387978455940805, 0.007818090343614971]}}
    r = _run_at(scene, tol)
    assert r.status == 0, r.message
    kinds = [(e["kind"], e.get("end"), e.get("at")) for e in r.events]
    push = r.events[:4]
    assert kinds[:4] == [("branch_point", None, None), ("rolling_contact", "left", None),
                         ("limit_point", None, None), ("rolling_contact", "right", None)]
    i = kinds.index(("branch_point", None, "tips"))
    back = r.events[i:]
    assert [k[:2] for k in kinds[i:]] == [("branch_point", None), ("unroll", "left"),
                                         ("limit_point", None), ("unroll", "right"),
                                         ("branch_point", None)]
    assert back[0]["followed"] == "bifurcating" and back[-1]["rejoined"]
    for ours, theirs in zip(back[1:], push[::-1]):
        assert ours["dy"] == pytest.approx(theirs["dy"], abs=10 * tol)
        assert ours["P"] == pytest.approx(theirs["P"], abs=10 * tol * max(1.0, theirs["P"]))
    assert back[0]["dy"] == pytest.approx(back[1]["dy"], abs=tol)
    rows = r.points.rows
    turn = int(np.argmax([row["dy"] for row in rows]))           # the release from here
    for lo, hi in ((back[3]["dy"], back[1]["dy"]), (back[4]["dy"], back[3]["dy"])):
        row = next(row for row in rows[turn:] if lo + 1e-3 < row["dy"] < hi - 1e-3)
        fresh = run({**scene, "load": {"path": [0.0, row["dy"]]},
                     "solver": {"tol": tol}}).points.rows[-1]
        assert fresh["dy"] == pytest.approx(row["dy"], abs=tol)       # the waypoint, to tol
        assert row["P"] == pytest.approx(fresh["P"], abs=10 * tol * max(1.0, fresh["P"]))
        assert abs(row["x_p"]) == pytest.approx(abs(fresh["x_p"]), abs=10 * tol)


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_fold_where_both_tips_come_back_together_is_a_fold_not_a_branch_point(tol):
    """A 140.4 deg arch on springs (k = 18.4) under a held indenter and force
    control (``random_scenes --focus tolerance --draw releases``, seed 132).
    Both ends roll; at P = 36.22 both contacts come back to their tips at a fold
    in P. At tol 1e-6 the two unrolls were located a little apart and rolled
    and unrolled there; the new rule for a release whose sways both turn back
    then snapped from a branch point at the tips (and found no landing, -2),
    where the cycle's rule finds the fold (as at 1e-9). That rule stands down
    where the ends' transitions have gone back and forth at the point already.
    Independent checks: the same events at both tols, and the fold's P is a
    displacement-controlled push's at its dy (10 tol)."""
    scene = {"arch": {"phi_deg": 140.39642820273872},
             "ends": {"support": "spring", "k": 18.441505929340167},
             "load": {"indenter": "held", "control": "force",
                      "path": [0.0, 53.64255126451006, 4.846328934042068]},
             "solver": {"tol": tol}}
    r = run(scene)
    assert r.status == 2, r.message
    assert [(e["kind"], e.get("end")) for e in r.events] == [
        ("rolling_contact", "both"), ("fold", "both"), ("substrate_contact", None)]
    fold = r.events[1]
    pushed = run({**scene, "load": {"indenter": "held", "path": [0.0, fold["dy"]]}})
    assert pushed.points.rows[-1]["P"] == pytest.approx(fold["P"], abs=10 * tol * fold["P"])


def test_the_half_arch_folds_where_its_contact_comes_back_to_its_tip_on_the_arclength_protocol():
    """A 159.5 deg friction arch (mu = 0.276), pushed under the arclength
    protocol (seed 475 of the variant draws): its ends slip in, and the contact
    that rolled comes back to the tip at a fold. The half arch's cycle there was
    read as two ends, "both" (the roll's event) and "right" (the unroll's), and
    the run raised AttributeError (the half arch has no mirror test). Now it
    folds, on along the released branch, the loading undone, with the cycle's
    round taken back (no roll or unroll at the fold). Checked at two tols: the
    fold is the full arch's, at its dy and P to 10 tol, and the quasi-static
    push's search meets the roll there too. On the full arch both ends stick at
    the fold and slip again together, as the half arch's one end does (by the
    fewest changes alone, one end stuck there and the path went asymmetric)."""
    scene = {"arch": {"phi_deg": 159.46391226998583},
             "ends": {"support": "friction", "mu": 0.27646248549706065},
             "load": {"path": [0.0, 0.4656199301289121], "protocol": "arclength"}}
    q = run({**scene, "load": {**scene["load"], "protocol": "quasistatic"},
             "solver": {"tol": 1e-9}})
    roll = next(e for e in q.events if e["kind"] == "rolling_contact")
    assert roll.get("during") == "snap"
    for tol in (1e-6, 1e-9):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.model.startswith("half_arch")
        assert r.status == 1, r.message
        fold = next(e for e in r.events if e["kind"] == "fold")
        assert fold["at"] == "contact's unroll" and fold["end"] == "both"
        assert not [e for e in r.events if e["kind"] in ("rolling_contact", "unroll")]
        full = run({**scene, "solver": {"tol": tol, "model": "full"}})
        ffold = next(e for e in full.events if e["kind"] == "fold")
        assert ffold["at"] == fold["at"] and ffold["end"] == "both"
        for a in (ffold, roll):
            assert a["dy"] == pytest.approx(fold["dy"], abs=10 * tol)
            assert a["P"] == pytest.approx(fold["P"], abs=10 * tol * fold["P"])
        # the full arch's two ends at one point are the half arch's "both"
        paired, ev = [], [e for e in full.events if e["kind"] != "lift_off"]
        while ev:
            e = ev.pop(0)
            if ev and e.get("end") == "left" and ev[0].get("end") == "right" \
                    and ev[0]["kind"] == e["kind"] and ev[0]["dy"] == e["dy"]:
                e = {**ev.pop(0), "end": "both"}
            paired.append(e)
        half = [e for e in r.events if e["kind"] != "lift_off"]
        assert [(e["kind"], e["end"]) for e in paired] == [(e["kind"], e["end"]) for e in half]
        for a, b in zip(paired, half):
            assert a["dy"] == pytest.approx(b["dy"], abs=10 * tol)
            assert a["P"] == pytest.approx(b["P"], abs=10 * tol * max(1.0, b["P"]))


def test_a_collocated_sways_return_is_its_branch_point_on_either_model():
    """An 85.2 deg hinged arch under a free indenter, collocated at tol 1e-8,
    pushed past its sidesway point and released (seed 457 of ``--focus
    models``): the sway comes back to its branch point. On the collocated full
    arch the rejoin was the point the path met, within the event's zone: 2.8e-7
    past the branch point in dy (28 tol) where the run began on the half arch.
    It is now located by shooting on the symmetric states, the same unknowns
    (``_branch_point_on_full``). Checked: on both models the rejoin is the
    push's branch point, which the half arch's antisymmetric determinant
    located, to 10 tol in dy and P."""
    tol = 1e-8
    scene = {"arch": {"phi_deg": 85.18391004327134}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.18131513813993475, 0.04763477396326855],
                      "indenter": "free"},
             "solver": {"tol": tol, "method": "collocation"}}
    push = next(e for e in run(scene).events if e["kind"] == "branch_point")
    for model in ("auto", "full"):
        r = run({**scene, "solver": {**scene["solver"], "model": model}})
        assert r.status == 0, r.message
        back = [e for e in r.events if e["kind"] == "branch_point" and e.get("rejoined")]
        assert len(back) == 1
        assert back[0]["dy"] == pytest.approx(push["dy"], abs=10 * tol)
        assert back[0]["P"] == pytest.approx(push["P"], abs=10 * tol * push["P"])
        assert r.points["residual"].max() <= tol


def test_a_sway_within_the_first_step_of_a_run_is_seen():
    """A 177.6 deg arch on soft springs (k = 0.116) under a free indenter
    (``random_scenes --focus tolerance --draw releases``, seed 132): its
    antisymmetric determinant is 2e-5 at rest and changes sign at dy = 2.5e-4,
    within the run's first step. The engine disarmed it there (within 100 tol
    of zero, as an event the start was located on), and at tol 1e-6 the run
    went on symmetric (a contact stop, 2; at 1e-9 the sway and the tip-over,
    1). Independent check: the full arch's bordered determinant, another
    matrix of another model, changes sign at the same dy (10 tol), and both
    runs end at the same lift-off."""
    tol = 1e-6
    scene = _soft_springs_177(tol, [0.0, 0.40935175883023, 0.03489405252111105])
    half = run(scene)
    full = run({**scene, "solver": {"tol": tol, "model": "full"}})
    assert half.model.startswith("half") and full.model.startswith("full")
    _sway_and_lift_off_alike(half, full, tol)


def _soft_springs_177(tol, path, **solver):
    """The 177.6 deg arch on soft springs (k = 0.116) under a free indenter, which
    sways at dy = 2.5e-4 and lifts off (seed 132 of the releases tolerance run)."""
    return {"arch": {"phi_deg": 177.62367905799397},
            "ends": {"support": "spring", "k": 0.11593586308020128},
            "load": {"indenter": "free", "path": path}, "solver": {"tol": tol, **solver}}


def _sway_and_lift_off_alike(r1, r2, tol):
    """Both runs sway and lift off (status 1), their two events within 10 tol."""
    for r in (r1, r2):
        assert r.status == 1, r.message
        assert [e["kind"] for e in r.events] == ["branch_point", "lift_off"]
    for a, b in zip(r1.events, r2.events):
        assert a["dy"] == pytest.approx(b["dy"], abs=10 * tol)
        assert a["P"] == pytest.approx(b["P"], abs=10 * tol)


@pytest.mark.parametrize("model", ["auto", "full"])
def test_a_sway_just_past_a_legs_restart_is_seen(model):
    """The 177.6 deg arch on soft springs above, pushed to dy = 1e-4, back to
    5e-5 and on: both turning waypoints lie short of its sway (2.5e-4), where
    the half arch's antisymmetric determinant is within 100 tol of zero in raw
    units. Each leg's restart disarmed it as one the restart was located on, it
    armed again past the sway, and the run went on symmetric to a contact stop
    (2), nothing said. Its margin is now in arclength (``Event.scale_free``).
    Independent check: the plain push's branch point and lift-off (a spring
    arch is elastic before it sways: the small round trip changes nothing), on
    the half arch and on the full arch (its bordered determinant, another
    matrix), to 10 tol."""
    tol = 1e-6
    r = run(_soft_springs_177(tol, [0.0, 1e-4, 5e-5, 0.4], model=model))
    plain = run(_soft_springs_177(tol, [0.0, 0.4], model=model))
    _sway_and_lift_off_alike(r, plain, tol)


@pytest.mark.parametrize("tol", [1e-6, 1e-8])
def test_a_release_onto_an_unstable_stretch_whose_sways_turn_back_snaps_onto_the_sway(tol):
    """A 163.6 deg hinged arch under a free indenter and force control (a scan of
    force-controlled releases), pushed to P = 31.8 and released to 3.57. On the
    push the sway (right hinge pressed) reaches a fold in P (8.9633) just before
    the state where the left hinge touches too (P = 8.9626): a snap onto both
    hinges pressed. Released to that state, the symmetric branch below, both
    hinges released, is unstable to sidesway, and the one-sided sways both go up
    in P from it, against the release: no branch goes on. The path went down
    the unstable stretch (x_p = 0 to the end, dy = 0.036, nothing said). Now a
    subcritical branch point at the hinges and a snap at fixed P along the sway,
    over its fold and down onto the push's stable sway. Independent checks: the
    landing and the last waypoint are a fresh push's to the same P (dy, |x_p| to
    10 tol), swayed."""
    scene = {"arch": {"phi_deg": 163.5731792505262}, "ends": {"support": "pinned"},
             "load": {"indenter": "free", "control": "force",
                      "path": [0.0, 31.75743870423129, 3.573411042635774]},
             "solver": {"tol": tol}}
    r = run(scene)
    assert r.status == 0, r.message
    *_, bp, released, snap = r.events
    assert (bp["kind"], bp["at"], bp["followed"], bp.get("subcritical")) == (
        "branch_point", "hinges", "bifurcating", True)
    assert released["kind"] == "end_released" and released["dy"] == bp["dy"]
    assert snap["kind"] == "snap" and snap["cause"] == "branch point"
    assert snap["P_after"] == pytest.approx(bp["P"], abs=10 * tol * bp["P"])
    rows = r.points.rows
    landing = next(row for row in rows if row["dy"] == snap["dy"])
    for row, P in ((landing, snap["P_after"]), (rows[-1], scene["load"]["path"][-1])):
        fresh = run({**scene, "load": {**scene["load"], "path": [0.0, P]}}).points.rows[-1]
        assert abs(fresh["x_p"]) > 0.02
        assert row["dy"] == pytest.approx(fresh["dy"], abs=10 * tol)
        assert abs(row["x_p"]) == pytest.approx(abs(fresh["x_p"]), abs=10 * tol)


@pytest.mark.parametrize("tol", [1e-6, 1e-8])
def test_a_release_through_the_tips_state_whose_sways_turn_back_snaps_onto_the_sway(tol):
    """The same at the tips' state: a 136.6 deg arch on springs (k = 19.3) under a
    held indenter and force control (``random_scenes --focus releases``, seed
    131). The push's sway (left end rolled) folds in P (21.4736) just before the
    right tip comes down (21.4668): a snap onto both rolled. Released to that
    state, both unrolled is unstable to sidesway and both one-sided sways go up
    in P: a subcritical branch point at the tips, and a snap at fixed P along
    the sway (left end unrolled, right rolled). Before, the path went on down
    the unstable symmetric stretch. Independent check: the landing is the
    push's sway, mirrored: a displacement-controlled push to the landing's dy
    has its P (10 tol), with the left end rolled where the landing has the
    right."""
    scene = {"arch": {"phi_deg": 136.6240950980851},
             "ends": {"support": "spring", "k": 19.32750028909189},
             "load": {"indenter": "held", "control": "force",
                      "path": [0.0, 22.32958421665802, 4.0408497279772915]},
             "solver": {"tol": tol}}
    r = run(scene)
    assert r.status == 0, r.message
    i = next(i for i, e in enumerate(r.events) if e.get("at") == "tips")
    bp, unroll, snap = r.events[i:i + 3]
    assert bp["subcritical"] and bp["followed"] == "bifurcating"
    assert (unroll["kind"], unroll["end"], snap["kind"]) == ("unroll", "left", "snap")
    landing = next(row for row in r.points.rows if row["dy"] == snap["dy"])
    assert landing["s_contact_right"] < 1.0 and landing.get("s_contact_left") is None
    pushed = run({**scene, "load": {"indenter": "held", "path": [0.0, snap["dy"]]}})
    last = pushed.points.rows[-1]
    assert [(e["kind"], e.get("end")) for e in pushed.events] == [
        ("branch_point", None), ("rolling_contact", "left")]
    assert last["s_contact_left"] == pytest.approx(landing["s_contact_right"], abs=10 * tol)
    assert last["P"] == pytest.approx(snap["P_after"], abs=10 * tol * last["P"])


@pytest.mark.parametrize("tol", [1e-6, 1e-8])
def test_a_landing_just_past_a_switch_on_the_search_is_seen(tol):
    """A 176.7 deg hinged arch under a free indenter and force control (a scan of
    force-controlled releases). Its branch point (P = 0.0214535) is subcritical:
    the sway's P falls by 2.2e-5 to where the right hinge presses, then rises
    steeply, so the snap lands just past the press. The search restarted at the
    press with its landing event disarmed (within 100 tol of the control, as
    an event the restart was located on), stepped over the crossing, and went
    round the sway and its mirror image to no landing (-2). The landing event is
    now armed wherever the search restarts away from its own start. Independent
    check: the same arch under displacement control, pushed to the landing's dy
    along the sway, has the same P (10 tol), x_p and pressed right hinge."""
    scene = {"arch": {"phi_deg": 176.693097811799}, "ends": {"support": "pinned"},
             "load": {"indenter": "free", "control": "force",
                      "path": [0.0, 26.80027847696695, 0.7495949366950979]},
             "solver": {"tol": tol}}
    r = run(scene)
    assert r.status == 0, r.message
    bp, pressed, snap = r.events[:3]
    assert [e["kind"] for e in (bp, pressed, snap)] == ["branch_point", "end_pressed", "snap"]
    assert snap["P_after"] == pytest.approx(bp["P"], abs=10 * tol)
    landing = next(row for row in r.points.rows if row["dy"] == snap["dy"])
    assert landing["state_right"] == "pressed" and landing["state_left"] == "pinned"
    pushed = run({**scene, "load": {"indenter": "free", "path": [0.0, snap["dy"]]}})
    last = pushed.points.rows[-1]
    assert [e["kind"] for e in pushed.events] == ["branch_point", "end_pressed"]
    assert last["state_right"] == "pressed"
    assert last["P"] == pytest.approx(snap["P_after"], abs=10 * tol * max(1.0, last["P"]))
    assert last["x_p"] == pytest.approx(landing["x_p"], abs=10 * tol)


@pytest.mark.parametrize("tol", [1e-6, 1e-8])
def test_a_search_along_the_symmetric_branch_goes_through_both_unrolls(tol):
    """A 155.1 deg arch on springs (k = 28.2) under a held indenter and force
    control (``random_scenes --focus releases``, seed 131). Both ends roll
    (dy = 0.134), P peaks at 45.46 (a fold: a snap), and the search follows the
    symmetric branch, both rolled, until both contacts come back to their tips
    together (dy = 0.666). There one unroll is located first, and the rule for
    the ends' symmetric state took both ends rolled again, the way P must go to
    reach the control: the branch it had come along, reversed. The search
    retraced itself to its start (-2). It now goes on with both unrolled, as a
    search goes on through any transition, and meets the substrate under the
    load point before any landing (status 2, said). Independent check: the same
    arch under displacement control, whose path (its own fold at the unroll,
    and a snap onto this branch) reaches the search's states: P at two of its
    dy on the last stretch, to 10 tol."""
    scene = {"arch": {"phi_deg": 155.10250636255773},
             "ends": {"support": "spring", "k": 28.187208892338155},
             "load": {"indenter": "held", "control": "force",
                      "path": [0.0, 58.77441930762883, 15.43974675683693]},
             "solver": {"tol": tol}}
    r = run(scene)
    assert r.status == 2, r.message
    assert "before any landing" in r.message
    kinds = [(e["kind"], e.get("during")) for e in r.events]
    assert kinds == [("rolling_contact", None), ("fold", None), ("unroll", "snap"),
                     ("unroll", "snap"), ("substrate_contact", "snap")]
    assert r.events[2]["dy"] == pytest.approx(r.events[3]["dy"], abs=tol)
    rows = r.unstable[-1].rows
    low = int(np.argmin([row["dy"] for row in rows]))
    up = [row for row in rows[low:] if 0.67 < row["dy"] < 0.70]
    assert all(row["x_p"] == 0.0 for row in rows)
    for row in (up[0], up[-1]):
        pushed = run({**scene, "load": {"indenter": "held", "path": [0.0, row["dy"]]}})
        assert [e["kind"] for e in pushed.events][-2:] == ["fold", "snap"]
        assert pushed.points.rows[-1]["P"] == pytest.approx(row["P"], abs=10 * tol * row["P"])


@pytest.mark.parametrize("tol", [1e-6, 1e-8])
def test_a_search_back_at_a_branch_point_lands_just_past_it_on_the_symmetric_branch(tol):
    """A 167.0 deg hinged arch under a free indenter and force control (a scan of
    force-controlled releases), pushed to P = 8.32 and released to 0.194. The
    release goes back along the sway from the hinges' state; the sway's P is
    least where the right hinge lets go (P = 0.3530), a fold, and the snap's
    search comes back along the sway to the branch point (P = 0.3576) and onto
    the symmetric branch, stable below it, the way P falls: the landing is there,
    0.0046 below the branch point. The step off the branch point (a fixed scaled
    offset) went 0.0075 down in P, past it, and the search ran on down the
    symmetric branch to P = -490 without a landing (-2 at tol 1e-6; a stall,
    -1, at 1e-8). Now the crossing inside the step is found at the control
    itself. Independent checks: the landing and the last waypoint are a fresh
    push's (force control, no events: the stable symmetric branch below the
    branch point) to P_after and to 0.194, dy to 10 tol."""
    scene = {"arch": {"phi_deg": 166.97655612457436}, "ends": {"support": "pinned"},
             "load": {"indenter": "free", "control": "force",
                      "path": [0.0, 8.320043767653592, 0.19373255668131442]},
             "solver": {"tol": tol}}
    r = run(scene)
    assert r.status == 0, r.message
    *_, fold, rejoin, snap = r.events
    assert (fold["kind"], rejoin["kind"], snap["kind"]) == ("fold", "branch_point", "snap")
    assert rejoin["rejoined"] and rejoin["during"] == "snap"
    assert snap["P_after"] < rejoin["P"] and snap["dy"] < rejoin["dy"]
    landing = next(row for row in r.points.rows if row["dy"] == snap["dy"])
    assert landing["model"] == "half" and landing["residual"] <= tol
    for P, dy in ((snap["P_after"], snap["dy"]), (scene["load"]["path"][-1],
                                                   r.points.rows[-1]["dy"])):
        fresh = run({**scene, "load": {**scene["load"], "path": [0.0, P]}})
        assert fresh.status == 0 and not fresh.events
        assert dy == pytest.approx(fresh.points.rows[-1]["dy"], abs=10 * tol)


@pytest.mark.parametrize("tol", [1e-6, 1e-8])
def test_a_small_snap_off_a_branch_point_is_a_landing_not_its_start(tol):
    """A 170.7 deg arch on springs (k = 1.36) under a held indenter and force
    control (``random_scenes --focus tolerance --draw releases``, seed 132). Its
    branch point (P = 1.71425) is subcritical, and the snap along the sway lands
    4.3e-5 further in dy, the left end rolled. A search's crossing was taken for
    its own start where dy alone matched to 100 tol, so at tol 1e-6 the run
    ended (-2, "came back to the state the snap started from"); at 1e-9 it
    landed. Now the whole state, or its mirror image, must match. Independent
    check: the landing is a displacement-controlled push's state at its dy, with
    the same P (10 tol), reaction Q and rolled left end."""
    scene = {"arch": {"phi_deg": 170.6725118853414},
             "ends": {"support": "spring", "k": 1.3580265191942291},
             "load": {"indenter": "held", "control": "force",
                      "path": [0.0, 18.996635380725845, 0.9730704557235673]},
             "solver": {"tol": tol}}
    r = run(scene)
    assert r.status == 0, r.message
    bp, rolled, snap = r.events[:3]
    assert (bp["kind"], rolled["kind"], rolled["end"], snap["kind"]) == (
        "branch_point", "rolling_contact", "left", "snap")
    assert snap["cause"] == "branch point"
    assert snap["dy"] - snap["dy_snap"] < 100 * 1e-6      # within the old margin
    landing = next(row for row in r.points.rows if row["dy"] == snap["dy"])
    pushed = run({**scene, "load": {"indenter": "held", "path": [0.0, snap["dy"]]}})
    last = pushed.points.rows[-1]
    assert [(e["kind"], e.get("end")) for e in pushed.events] == [
        ("branch_point", None), ("rolling_contact", "left")]
    assert last["P"] == pytest.approx(snap["P_after"], abs=10 * tol * last["P"])
    assert last["Q"] == pytest.approx(landing["Q"], abs=10 * tol)
    assert abs(landing["Q"]) > 1e4 * tol       # not the symmetric start
    assert last["s_contact_left"] == pytest.approx(landing["s_contact_left"], abs=10 * tol)


def test_a_small_snap_off_a_branch_point_on_release_lands_at_every_tol():
    """A 148.0 deg hinged arch under a free indenter (``random_scenes --focus
    pinned``, seed 34), pushed until both rods lie and released. At dy = 0.45775
    the symmetric release meets a subcritical branch point, and the snap at that
    dy lands on a small sway (x_p = 0.0093, the left rod lifted to a pressed
    hinge) with P 3.5e-3 above the branch point's: inside the old test's margin
    of 100 tol in P (4.3e-3 at P = 43, tol 1e-6), where the run ended (-2). Now
    it lands at tol 1e-6 too. Independent check: the run at tol 1e-8, whose
    margin (4.3e-5) is far below the jump, lands at the same P and x_p (10 tol
    of tol 1e-6)."""
    def released(tol):
        scene = {"arch": {"phi_deg": 147.99173873486296}, "ends": {"support": "pinned"},
                 "load": {"path": [0.0, 0.6140778619617135, 0.2587212018377732],
                          "indenter": "free"}, "solver": {"tol": tol}}
        r = run(scene)
        assert r.status == 0, r.message
        i = next(i for i, e in enumerate(r.events)
                 if e["kind"] == "branch_point" and e["dy"] > 0.4)
        snap = next(e for e in r.events[i:] if e["kind"] == "snap")
        assert snap["cause"] == "branch point"
        landing = next(row for row in r.points.rows if row["dy"] == snap["dy"])
        assert (landing["state_left"], landing["state_right"]) == ("pressed", "lying")
        return snap, landing

    snap, landing = released(1e-6)
    assert 1e3 * 1e-6 < snap["P_after"] - snap["P_before"] < 100 * 1e-6 * snap["P_before"]
    tight, tight_landing = released(1e-8)
    assert snap["P_after"] == pytest.approx(tight["P_after"], abs=10 * 1e-6 * snap["P_after"])
    assert landing["x_p"] == pytest.approx(tight_landing["x_p"], abs=10 * 1e-6)


def test_a_self_gap_already_negative_where_a_roll_starts_stops_at_the_contact():
    """A 170.4 deg friction arch (mu = 0.45) under a held indenter at e/R = 0.78
    (off-centre tolerance sweep, seed 143): the left end slips and the arch
    snaps; on the search the right tip rolls, then the left, and the tips touch
    (status 2, "the arch touches itself"). At tol 1e-9 the left tip's roll put
    the full arch's self gap at -1.4e-5 where the rolled model starts (the gap's
    magnitude is not continuous across the models), so the contact never fired
    and the search went on through the overlap (-2, no landing in 50 of
    arclength). Independent check: tol 1e-6, where both are located in one
    step; the same stop and the contact at its dy to 100 tol of 1e-6."""
    scene = {"arch": {"phi_deg": 170.35003146262648},
             "ends": {"support": "friction", "mu": 0.4487368194778295},
             "load": {"path": [0.0, 0.4290430840567959], "offset": 0.7793465748514778,
                      "indenter": "held"}}

    def touch(tol):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 2 and "touches itself" in r.message, r.message
        return r.events[-1]

    loose, tight = touch(1e-6), touch(1e-9)
    assert loose["kind"] == tight["kind"] == "self_contact"
    assert tight["during"] == "snap"
    assert tight["dy"] == pytest.approx(loose["dy"], abs=100 * 1e-6)


def test_a_slide_that_friction_holds_where_it_starts_is_no_snap():
    """A 166.6 deg friction arch (mu = 0.28) under a held indenter at e/R = -0.51
    (off-centre tolerance sweep, seed 143). At dy = 0.0249 the right end reaches
    its cone's edge while the left end's slip would reverse; the jump's search
    ends where the left end would pull on the substrate (-2). At tol 1e-9 the
    stick/slip rules cycled at the jump's start, the right end "slid" by 5e-16 and
    friction held it there: each of two such slides was recorded as a snap with
    a drop of 1e-14. Further on, the left end's fy and its friction margin vanish
    together (the arch unloaded): with the cone a point, the margin's sign is
    round-off, and an end located at its limit there lifts off. (On one machine
    its limit came 3e-16 in dy first at tol 1e-9, and the end slid on at
    P ~ 1e-14.) Independent check: tol 1e-8, where the rules do not cycle; the
    same events, each at its dy to 100 tol of 1e-8."""
    scene = {"arch": {"phi_deg": 166.58779246538208},
             "ends": {"support": "friction", "mu": 0.27521707133091333},
             "load": {"path": [0.0, 0.3373627569695107], "offset": -0.5057483726349654,
                      "indenter": "held"}}

    def events(tol):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == -2 and "would pull on the substrate" in r.message, r.message
        return r.events

    loose, tight = events(1e-8), events(1e-9)
    assert not [e for e in tight if e["kind"] in ("snap", "slide")]
    assert [(e["kind"], e.get("end")) for e in tight] == \
        [(e["kind"], e.get("end")) for e in loose]
    for a, b in zip(tight, loose):
        assert a["dy"] == pytest.approx(b["dy"], abs=100 * 1e-8)


def test_a_small_force_rate_off_a_branch_point_of_no_symmetry_keeps_its_sign():
    """A 126.8 deg arch, hinged on the left and on friction (mu = 0.3) on the
    right, under a free indenter (pinned tolerance sweep, seed 142): the path
    steps off a branch point of no symmetry onto the bifurcating branch, where P
    is stationary to 1e-7 over 4e-4 in dy and has a minimum. At tol 1e-6 P's rate
    at the step off was within the engine's disarm margin (100 tol), and the
    limit point went unseen. Independent check: tol 1e-9, whose margin is far
    below that rate; the same events, the limit point at its dy to 100 tol of
    1e-6."""
    scene = {"arch": {"phi_deg": 126.82691577809842},
             "ends": {"left": {"support": "pinned"},
                      "right": {"support": "friction", "mu": 0.3}},
             "load": {"path": [0.0, 0.29248882585912434, 0.06636657688329095],
                      "indenter": "free"}}

    def events(tol):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 0, r.message
        return r.events

    loose, tight = events(1e-6), events(1e-9)
    assert "limit_point" in [e["kind"] for e in loose]
    assert [(e["kind"], e.get("end")) for e in tight] == \
        [(e["kind"], e.get("end")) for e in loose]
    for a, b in zip(tight, loose):
        assert a["dy"] == pytest.approx(b["dy"], abs=100 * 1e-6)
        assert a["P"] == pytest.approx(b["P"], abs=100 * 1e-6 * abs(b["P"]))


@pytest.mark.parametrize("protocol", ["quasistatic", "arclength"])
def test_a_force_maximum_just_past_a_sways_branch_point_is_seen_at_every_tol(protocol):
    """A 126.8 deg hinged arch under a free indenter (variant tolerance sweep,
    seed 185): it sways at dy = 0.05111, and P rises 6e-6 along the sway to a
    maximum 1e-3 further in dy. There P's rate vanishes by nature at the step
    off (P is even in the sway's amplitude), so the engine starts its
    limit_point event afresh; in raw units (100 tol) the rate never left that
    margin before its root at tol 1e-6, and the maximum went unseen. Its margin
    is now 100 tol of arclength, as the determinant's. Independent check: tol
    1e-9; the same events, each at its dy and P to 100 tol of 1e-6."""
    scene = {"arch": {"phi_deg": 126.80068780974325}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.548809033590522], "indenter": "free",
                      "protocol": protocol}}

    def events(tol):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 0, r.message
        return r.events

    loose, tight = events(1e-6), events(1e-9)
    assert [e["kind"] for e in loose][:2] == ["branch_point", "limit_point"]
    assert [(e["kind"], e.get("end")) for e in tight] == \
        [(e["kind"], e.get("end")) for e in loose]
    for a, b in zip(tight, loose):
        assert a["dy"] == pytest.approx(b["dy"], abs=100 * 1e-6)
        assert a["P"] == pytest.approx(b["P"], abs=100 * 1e-6 * abs(b["P"]))


def test_a_fold_just_past_a_sways_branch_point_is_seen_at_every_tol():
    """A 140.9 deg arch on frictionless ends, followed by arclength (variant
    tolerance sweep, seed 205): it sways at dy = 0.0277335, and along the sway dy
    falls by 1.9e-6 to a minimum (a fold; P falls 0.02 meanwhile) before it rises
    again. A step off the branch point, dy's rate was -6.5e-6, inside the fold
    event's raw disarm margin at tol 1e-6 (100 tol), and the fold went unseen.
    Its margin is 100 tol of arclength now. Independent checks: tol 1e-9 (the
    same events, each at its dy and P to 100 tol of 1e-6), and the path's own
    rows, whose dy is larger on both sides of the fold."""
    scene = {"arch": {"phi_deg": 140.92056314842097}, "ends": {"support": "frictionless"},
             "load": {"path": [0.0, 0.41638901487413216], "protocol": "arclength"}}
    runs = {tol: run({**scene, "solver": {"tol": tol}}) for tol in (1e-6, 1e-9)}
    loose, tight = (runs[t].events for t in (1e-6, 1e-9))
    assert [(e["kind"], e.get("end")) for e in loose][:3] == [
        ("branch_point", None), ("fold", None), ("lift_off", "right")]
    assert [(e["kind"], e.get("end")) for e in tight] == \
        [(e["kind"], e.get("end")) for e in loose]
    for a, b in zip(tight, loose):
        assert a["dy"] == pytest.approx(b["dy"], abs=100 * 1e-6)
        assert a["P"] == pytest.approx(b["P"], abs=100 * 1e-6 * max(1.0, abs(b["P"])))
    fold = loose[1]
    assert loose[0]["dy"] - fold["dy"] > 1e-6             # a turn, not the vertex
    dy = np.asarray(runs[1e-6].points["dy"])
    i = int(np.flatnonzero(dy == fold["dy"])[0])
    assert dy[i - 1] > dy[i] < dy[i + 1]


def test_a_held_contact_that_slides_into_a_lying_hinge_is_met_at_every_tol():
    """A 130.9 deg hinged arch under a free indenter at e/R = 0.259 (deep hinged
    tolerance sweep, seed 214): folded over, its right arm is held on the
    substrate at a point that slides left, onto the left hinge, whose rod lies
    on the substrate outward from it. Both lie on y = 0, so the arms' distance
    closes to zero at the touch with no depth to turn negative past it: at tol
    1e-9 one step carried the contact 5e-3 past the hinge, unseen, to a later
    grazing of the two rods. The arms' stretches on the substrate now overlap
    there, and the gap turns negative by how far the contact has gone in.
    Independent checks: tol 1e-6 against 1e-9, the same stop at the left tip to
    100 tol; and at the stop the right arm's contact is at the tip's abscissa."""
    scene = {"arch": {"phi_deg": 130.85152382376967}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.6578014598360992], "indenter": "free",
                      "offset": 0.25931141847840883}}
    stops = {}
    for tol in (1e-6, 1e-9):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 2 and "The left tip, standing on the substrate" in r.message
        stop = r.events[-1]
        assert stop["kind"] == "self_contact"
        p, u = r._states[-1]
        seg = p._segments(u, 401)
        xl, zl = seg["left"][2], seg["left"][3]
        xr, zr = seg["right"][2], seg["right"][3]
        tip = xl[-1]
        assert abs(zl[-1]) < 1e-12                       # the hinge on the substrate
        held = xr[np.argmin(np.abs(zr[1:-1])) + 1]       # the right arm's contact, not its tip
        assert held == pytest.approx(tip, abs=100 * tol)
        stops[tol] = stop
    assert stops[1e-6]["dy"] == pytest.approx(stops[1e-9]["dy"], abs=100 * 1e-6)
    assert stops[1e-6]["P"] == pytest.approx(stops[1e-9]["P"], abs=100 * 1e-6 * stops[1e-9]["P"])


def test_a_held_contact_short_of_a_lying_hinge_is_apart_by_its_distance_along_the_substrate():
    """The scene above, at tol 1e-9, stepped back from its stop by 1e-9 to 1e-6 in
    dy (40 states): the right arm's held contact is short of the left tip, both on the
    substrate. The rod, tangent to the substrate at its contact, passes above
    the tip by only kappa d^2 / 2 (1e-13 at d = 2e-7), within the curves'
    distance's TOUCH of it, and that distance read as a crossing there while
    the contact was still short (at a third of these states; the stop's
    location then depended on where the location's iterates fell, by up to
    3e-7 in dy). The arms meet on the
    substrate, so the gap is their distance along it. Independent check: on
    dense DOP853 shapes, the held contact's abscissa (its sample on the
    substrate) less the left tip's: the gap is positive, at most that, and
    that where the two meet on the substrate."""
    from elastica_bvp.numerics.continuation import newton_at_control
    scene = {"arch": {"phi_deg": 130.85152382376967}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.6578014598360992], "indenter": "free",
                      "offset": 0.25931141847840883}, "solver": {"tol": 1e-9}}
    r = run(scene)
    assert r.status == 2 and r.events[-1]["kind"] == "self_contact"
    p, u = r._states[-1]
    for back in np.geomspace(1e-9, 1e-6, 40):
        v = newton_at_control(p, u, u[-1] - back, 1e-12)[0]
        p._cache.clear()
        gap = p.contact_gaps(v)["self"]
        seg = p._segments(v, 4001, 1e-12)
        xr, zr = seg["right"][2], seg["right"][3]
        inner = slice(1, len(zr) - 1)                    # the contact, not the tip
        x_c = xr[inner][np.argmin(np.abs(zr[inner]))]
        d = abs(x_c - seg["left"][2][-1])
        # the curves' distance is at most the contact's from the tip, and near the
        # touch, where the two meet on the substrate, it is that
        assert 0 < gap <= d * (1 + 1e-6) + 1e-12, (back, gap, d)
        if back <= 2e-7:
            assert gap == pytest.approx(d, rel=1e-6), (back, gap, d)


def _tip_offset(p, v, n=40001, toucher="right", other="left", back=0.0):
    """The toucher's signed distance from the other arm, at ``back`` (arc length)
    before its tip, on dense DOP853 shapes (n samples; the chords' sagitta is
    3e-10 here): positive on the other arm's right-hand side from the load point."""
    seg = p._segments(v, n, 1e-12)
    s_t = seg[toucher][0]
    k_t = int(np.argmin(np.abs(s_t - (s_t[-1] - back))))
    tip = np.array([seg[toucher][2][k_t], seg[toucher][3][k_t]])
    pts = np.column_stack([seg[other][2], seg[other][3]])
    a, b = pts[:-1], pts[1:]
    ab = b - a
    t = np.clip(((tip - a) * ab).sum(1) / (ab * ab).sum(1), 0.0, 1.0)
    foot = a + t[:, None] * ab
    k = int(np.argmin(np.linalg.norm(tip - foot, axis=1)))
    w = tip - foot[k]
    return float(np.sign(ab[k, 1] * w[0] - ab[k, 0] * w[1]) * np.linalg.norm(w))


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_two_tails_passing_each_other_meet_where_the_tip_goes_through(tol):
    """A 168.8 deg friction arch (mu = 0.117, held indenter; seed 332): both ends
    roll, and their tails pass each other near the substrate. The right tip
    meets the left arm beside the left's rolling contact at 0.7 deg, while the
    left tip lies 1.8e-3 above the right arm. The self gap refined only the
    nearest sampled pair, the left tip's, and read 1.8e-3 while the right tip
    went 3e-7 through the left arm, for 4.4e-5 in dy. The touch was located
    where the nearest samples changed: at tol 1e-6 taken for the tip (held, and
    the hold stalled, -1), at 1e-7 and tighter for a point 2.6e-5 behind it (2).
    Now the touch is the tip's at every tol, and the run stops there: held, the
    contact would have to pull, and released the tip would cross.

    Independent check, the right tip's distance from the left arm on dense
    DOP853 shapes: stepped back from the stop by 1e-6 to 1e-4 in dy, the tip is
    clear of the arm; at the stop it is on it, to 100 tol."""
    from elastica_bvp.numerics.continuation import newton_at_control
    r = run({"arch": {"phi_deg": 168.8429770105023},
             "ends": {"support": "friction", "mu": 0.11708380622489889},
             "load": {"path": [0.0, 0.41522814724947643]}, "solver": {"tol": tol}})
    assert r.status == 2, r.message
    touch = r.events[-1]
    assert (touch["kind"], touch["end"], touch["followed"]) == ("self_contact", "right", False)
    assert "The right tip meets the left end's tail" in r.message
    p, u = r._states[-1]
    assert abs(_tip_offset(p, u)) <= 100 * tol
    for back in np.geomspace(1e-6, 1e-4, 7):
        v = newton_at_control(p, u, u[-1] - back, 1e-12)[0]
        assert _tip_offset(p, v) > 0, back


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_tip_an_arm_comes_onto_is_held_on_the_side_it_was_on(tol):
    """A 155.7 deg friction arch (mu = 0.60, held indenter, e/R = -0.77; off-centre
    tolerance sweep, seed 363): both ends roll, and at dy = 0.5186 (P = 96.8) the
    right arm comes onto the left tip, which hardly moves: 1e-4 (scaled
    arclength) before the touch the arm is 4e-6 from the tip, and the tip is
    within 4e-8 of the touch's point. The side the tip is held on was read
    against that point, where the tip's offset along the arm's normal was
    round-off's (1.7e-10 at tol 1e-6, -2e-8 at 1e-9): held on
    the wrong side at tol 1e-6, the push fell as the loading went on, and the
    run stopped ("a snap would be due"). The side is now read at the arm's point
    nearest the tip before the touch, and both tols hold the tip to the waypoint.

    Independent check on dense DOP853 shapes: 1e-3 in dy before the touch, the
    left rod 1e-3 behind its tip is on one side of the right arm; along the
    hold it stays on that side, clear of the arm, and the push grows from zero."""
    from elastica_bvp.numerics.continuation import newton_at_control
    r = run({"arch": {"phi_deg": 155.7211650211368},
             "ends": {"support": "friction", "mu": 0.6033846462792649},
             "load": {"path": [0.0, 0.5268904241612217], "offset": -0.7697506678925282,
                      "indenter": "held"}, "solver": {"tol": tol}})
    assert r.status == 0, r.message
    touch = r.events[-1]
    assert (touch["kind"], touch["end"], touch["followed"]) == ("self_contact", "left", True)
    rows = [i for i, row in enumerate(r.points.rows) if row["dy"] > touch["dy"] + 10 * tol]
    assert len(rows) >= 3
    p0, u0 = r._states[rows[0] - 2]
    before = newton_at_control(p0, u0, touch["dy"] - 1e-3, 1e-12)[0]
    side = np.sign(_tip_offset(p0, before, toucher="left", other="right", back=1e-3))
    N = np.asarray(r.points["N_contact"])[rows]
    assert np.all(N > 0) and np.all(np.diff(N) > 0)
    for i in rows:
        p, u = r._states[i]
        assert side * _tip_offset(p, u, n=4001, toucher="left", other="right", back=1e-3) > 0, i


def test_a_branch_point_where_the_corrector_failed_about_it_is_located_to_tol():
    """The 148.0 deg hinged release of the test above: its branch point on the
    release (dy = 0.45775, both rods lying, on the full arch's symmetric branch)
    is where tols 1e-6 to 1e-8 agree to 3e-8. At tol 1e-9 Newton failed within
    7.7e-6 (scaled arclength) of it, the noise of the shots amplified along the
    sway mode by J's near-singularity, and the event was reported at that
    zone's edge, 4e-7 in dy off (400 tol). On a symmetric branch Newton and the
    tangent now hold the mirror symmetry as equations (``symmetry_rows``),
    where J is regular. Independent check: the location at tol 1e-9 agrees with
    that at 1e-8 to 10 tol of 1e-8, and neither is located only to a bracket."""
    def branch_point(tol):
        r = run({"arch": {"phi_deg": 147.99173873486296}, "ends": {"support": "pinned"},
                 "load": {"path": [0.0, 0.6140778619617135, 0.2587212018377732],
                          "indenter": "free"}, "solver": {"tol": tol}})
        assert r.status == 0, r.message
        return next(e for e in r.events if e["kind"] == "branch_point" and e["dy"] > 0.4)

    tight, loose = branch_point(1e-9), branch_point(1e-8)
    assert "located_within" not in tight and "located_within" not in loose
    assert tight["dy"] == pytest.approx(loose["dy"], abs=10 * 1e-8)


def test_a_branch_point_the_corrector_cannot_close_on_carries_its_bracket(tmp_path, capsys,
                                                                         monkeypatch):
    """The 148.0 deg release of the test above, with its symmetric branch's
    corrector as it was before it held the mirror symmetry (``symmetry_rows``
    off): Newton fails in a zone about the branch point at tol 1e-9, and the
    event is reported at the zone's edge, 4e-7 in dy (400 tol) from tol 1e-8's.
    Where that happens (today beside a sway's return to its branch point, 3 of
    167 branch points in 300 deep releases at tol 1e-8) the run must say so:
    the event carries the bracket the corrector could not close
    (``located_within``), summary.json counts it, the CLI prints it, and a run
    sweep's row counts it. Independent checks: the root lies in each run's range
    (a located-to-tol event's range is its point +- 10 tol), so the ranges of
    tols 1e-8 and 1e-9 overlap (without the bracket they do not); and the
    bracket's secant estimate of the root at 1e-9 is tol 1e-8's."""
    from elastica_bvp.elastica.full_arch import FullArch
    monkeypatch.setattr(FullArch, "symmetry_rows", lambda self, u, t: None)
    scene = {"arch": {"phi_deg": 147.99173873486296}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.6140778619617135, 0.2587212018377732],
                      "indenter": "free"}}

    def bracket(tol):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 0, r.message
        bp = next(e for e in r.events if e["kind"] == "branch_point" and e["dy"] > 0.44)
        lo, hi = bp["located_within"]["dy"] if "located_within" in bp else [bp["dy"]] * 2
        assert lo <= bp["dy"] <= hi
        assert r.summary().get("events_not_located_to_tol", 0) == sum(
            "located_within" in e for e in r.events)
        return r, bp, (lo - 10 * tol, hi + 10 * tol)

    tight, bp, (lo, hi) = bracket(1e-9)
    _, bp8, (lo8, hi8) = bracket(1e-8)
    assert lo <= hi8 and lo8 <= hi
    # the root on the secant of det [J; t] between the bracket's ends (second order
    # in its width) is where tol 1e-8 puts it, to 10 tol of 1e-8 (the reported
    # point, the bracket's far end, is 4e-7 off)
    secant = bp["located_within"]["secant"]
    assert lo <= secant["dy"] <= hi
    at8 = bp8.get("located_within", {}).get("secant", bp8)
    assert secant["dy"] == pytest.approx(at8["dy"], abs=10 * 1e-8)
    assert secant["P"] == pytest.approx(at8["P"], abs=10 * 1e-8 * at8["P"])
    # the bracket is the corrector's failure zone, not the step: well below 1e-4
    w = bp["located_within"]
    assert 1e-9 < w["scaled_arclength"] < 1e-4 and hi - lo < 1e-5
    assert w["P"][0] <= bp["P"] <= w["P"][1]
    # the CLI says it on the event's line
    path = tmp_path / "s.toml"
    path.write_text('[arch]\nphi_deg = 147.99173873486296\n[ends]\nsupport = "pinned"\n'
                    '[load]\npath = [0.0, 0.6140778619617135, 0.2587212018377732]\n'
                    'indenter = "free"\n[solver]\ntol = 1e-9\n')
    import elastica_bvp.cli as cli
    import elastica_bvp.runner as runner
    # the CLI imports run when it runs: it prints the tol-1e-9 run above, not a rerun
    monkeypatch.setattr(runner, "run", lambda scene, progress=None: tight)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out"), "--no-figures",
                     "--quiet"]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines()
                if ln.strip().startswith("branch_point") and f"{bp['dy']:.8g}" in ln)
    assert line.endswith("located only to dy in [{:.8g}, {:.8g}], dy = {:.8g} on the secant: "
                         "the corrector fails nearer its root)".format(*w["dy"],
                                                                      secant["dy"]))
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    n = tight.summary()["events_not_located_to_tol"]
    assert summary["events_not_located_to_tol"] == n >= 1
    # and a run sweep's row
    from elastica_bvp.sweep import load_sweep, run_sweep
    sw = load_sweep({"kind": "run", "tol": 1e-9, "base": scene,
                     "grid": {"arch.phi_deg": [scene["arch"]["phi_deg"]]}})
    run_sweep(sw, tmp_path / "sw", executor="serial", progress=False)
    rec = json.loads((tmp_path / "sw" / "results.jsonl").read_text())   # its one point
    assert rec["tol"] == 1e-9 and rec["events_not_located_to_tol"] == n


@pytest.mark.slow
def test_the_chain_released_through_the_hinges_state_sways_as_the_exact_release_does():
    """A 158.3 deg hinged arch under a free indenter (seed 34 of the deep hinged
    scenes), pushed past its snap and released to dy = 0.103. The exact release
    comes down the symmetric branch, both hinges pressed, to where both touch
    (dy = 0.1405); below, both released, that branch is unstable to sidesway
    (its antisymmetric determinant's sign is not the stress-free arch's), and the
    release goes on along the sway (a small snap onto the push's sway at 0.1336).
    Before, it went on down the symmetric stretch to the end (x_p = 0, P = 9.43).
    The paper's method, which has none of these rules, leaves the symmetric branch
    by itself on the way down (its sway grows from round-off, so a little later)
    and ends swayed as the exact release does: |x_p| at the last waypoint the
    exact one's within 10 %, the chain's error here (N = 41; its P is within 3-8 %
    of the exact along this path). (~60 s)"""
    scene = {"arch": {"phi_deg": 158.33522144329714}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.5906220903356583, 0.10296267633231919],
                      "indenter": "free"}}
    exact = run({**scene, "solver": {"tol": 1e-6}})
    chain = run({**scene, "solver": {"model": "chain"}, "chain": {"nodes": 41, "rate": 0.01}})
    assert exact.status == chain.status == 0
    assert any(e.get("at") == "hinges" for e in exact.events)
    x_exact, x_chain = exact.points["x_p"][-1], chain.points["x_p"][-1]
    assert abs(x_exact) > 0.2
    assert abs(x_chain) == pytest.approx(abs(x_exact), rel=0.1)
    dy = np.asarray(chain.points["dy"])
    turn = int(np.argmax(dy))
    # symmetric down to the hinges' state, as the exact release
    above = [abs(x) for d, x in zip(dy[turn:], chain.points["x_p"][turn:]) if 0.15 < d < 0.3]
    assert above and max(above) < 1e-3
    assert any(e["kind"] == "snap" and e["dy"] < 0.14 for e in chain.events)


def test_the_sway_test_agrees_with_the_full_arch_and_rejects_landings_past_a_branch_point():
    """HalfArch.sway_stable, the antisymmetric determinant's sign against the
    stress-free arch's, on the 167.1 deg hinged arch's symmetric branch (followed
    on the half arch): stable below its branch point, unstable above it (to where
    the hinges press). Independent check: the full arch's bordered determinant,
    another matrix of another model, changes sign at the same dy, to tol. A snap's
    search that crosses the control on that stretch does not land there
    (``_inadmissible``; a search does not follow branch points), unless the scene
    follows the symmetric branch."""
    tol = 1e-8
    sc = {**RELEASED_UNSTABLE, "load": {**RELEASED_UNSTABLE["load"], "path": [0.0, 0.07]},
          "solver": {"tol": tol, "follow": "symmetric"}}
    half = run(sc)
    full = run({**sc, "solver": {**sc["solver"], "model": "full"}})
    assert half.status == full.status == 0
    assert full.model.startswith("full")
    (bp,), (bp_full,) = ([e for e in r.events if e["kind"] == "branch_point"] for r in (half, full))
    assert bp_full["dy"] == pytest.approx(bp["dy"], abs=10 * tol)
    states = [(p, u, row["dy"]) for (p, u), row in zip(half._states, half.points.rows)
              if abs(row["dy"] - bp["dy"]) > 1e-4]
    assert {dy < bp["dy"] for _, _, dy in states} == {True, False}
    for p, u, dy in states:
        assert p.sway_stable(u) == (dy < bp["dy"]), dy
    drv = Driver(half._states[0][0], [0.0, 0.07], tol)
    for p, u, dy in (states[1], states[-1]):
        t = tangent(p, u, np.eye(len(u))[-1] / p.scale)
        why = drv._inadmissible(p, u, t)
        assert why == ("" if dy < bp["dy"] else "the symmetric state is unstable to sidesway")
    drv.follow = "symmetric"
    assert drv._inadmissible(p, u, t) == ""


def test_a_release_that_stays_symmetric_says_where_the_hinges_branch():
    """The same arch with ``follow = "symmetric"`` (the paper's setting): pushed
    and released along the symmetric branch, the hinges press and release at one
    state; the release records the branch point there (followed: symmetric), as
    it records the branch point's crossing at 0.0034 on the way down."""
    sc = {**RELEASED_UNSTABLE, "load": {**RELEASED_UNSTABLE["load"],
                                        "path": [0.0, 0.1, 0.0024163863469313616]},
          "solver": {"tol": 1e-6, "follow": "symmetric"}}
    r = run(sc)
    assert r.status == 0, r.message
    assert [(e["kind"], e.get("at"), e.get("followed")) for e in r.events] == [
        ("branch_point", None, "symmetric"), ("end_pressed", None, None),
        ("end_released", None, None), ("branch_point", "hinges", "symmetric"),
        ("branch_point", None, "symmetric")]
    assert r.events[2]["dy"] == r.events[3]["dy"]
    assert r.events[0]["dy"] == pytest.approx(r.events[4]["dy"], abs=10 * 1e-6)


def test_the_mirror_image_a_held_sway_takes_does_not_hang_on_round_off():
    """A 147.3 deg arch on springs (k = 12.3) under a held indenter (a random
    sweep's scene): released after a snap, it sways at dy = 0.344. Of the sway's
    two mirror images the run takes, by convention, the one whose load point
    moves to +x, or where it cannot move (a held indenter), the one whose right
    end's angle falls (the half arch's choice, which the full arch makes too:
    test_both_models_of_a_symmetric_scene_take_the_same_sway). The left end
    then rolls. The load point's component of the mode is round-off here
    (6e-10 at tol 1e-6, -3e-8 at 1e-9), and above 1e-9 it chose: the right end
    rolled at one tol, the left at the other. Independent check: the two
    tolerances give the same events, ends and all, up to the roll, at the same
    points to the looser tol."""
    scene = {"arch": {"phi_deg": 147.30000312134516},
             "ends": {"support": "spring", "k": 12.348567748455071},
             "load": {"path": [0.0, 0.5242631351036712, 0.22270075665592928]}}
    loose, tight = _run_at(scene, 1e-6), _run_at(scene, 1e-9)
    head = lambda r: r.events[:r.events.index(next(e for e in r.events
                                                   if e.get("end") in ("left", "right"))) + 1]
    a, b = head(loose), head(tight)
    assert [(e["kind"], e.get("end")) for e in a] == [(e["kind"], e.get("end")) for e in b]
    assert a[-1]["kind"] == "rolling_contact" and a[-1]["end"] == "left"
    assert any(e["kind"] == "branch_point" and e["followed"] == "bifurcating" for e in a)
    for e, f in zip(a, b):
        assert e["dy"] == pytest.approx(f["dy"], abs=10 * 1e-6)
        assert e["P"] == pytest.approx(f["P"], abs=10 * 1e-6 * max(1.0, f["P"]))


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_both_ends_slipping_under_a_free_indenter_on_a_symmetric_full_arch(tol):
    """A 50.4 deg arch on friction (mu = 0.82) under a free indenter, both ends
    slipping outward from the start, pushed to 0.119 and released to 0.049: the
    ends stick at the reversal and slip inward on the way back. The half arch
    follows the symmetric path, its sideways slide fixed by symmetry. The full
    arch asked for could not: the left end slipped first by round-off, the arch
    slid with it, and where the right slipped too the pair had no regular path
    (-4 at dy = 0.0024). Now both ends slip together, the load point held where
    symmetry puts it (``FullArch.gauged``; the events say "slide": "fixed by
    symmetry"). Independent checks: the full arch gives the half arch's events,
    its left and right at one point, and its P at every waypoint to 10 tol, with
    Q = 0 and x_p = 0 (the symmetric state's own) and each end's slide the half
    arch's; and a symmetric state is the same under a held indenter, whose P
    at the top is the same to 10 tol."""
    scene = sc(50.422569365214336, {"support": "friction", "mu": 0.824482143951937},
               [0.0, 0.11907284801202142, 0.049489718459176574], indenter="free", tol=tol)
    half = run(scene)
    full = run({**scene, "solver": {"tol": tol, "model": "full"}})
    assert half.status == full.status == 0, full.message
    a, b = _paired(half.events, tol), _paired(full.events, tol)
    assert [e[:2] for e in a] == [e[:2] for e in b] == [
        ("stick_to_slip", "both"), ("slip_to_stick", "both"), ("stick_to_slip", "both")]
    for ea, eb in zip(a, b):
        assert eb[2] == pytest.approx(ea[2], abs=10 * tol)
        assert eb[3] == pytest.approx(ea[3], abs=10 * tol * max(1.0, ea[3]))
    assert all(e.get("slide") == "fixed by symmetry"
               for e in full.events if e["kind"] == "stick_to_slip")
    top = int(np.argmax(half.points["dy"]))
    ftop = int(np.argmax(full.points["dy"]))
    for i, k in ((top, ftop), (-1, -1)):
        assert full.points["dy"][k] == pytest.approx(half.points["dy"][i], abs=1e-12)
        assert full.points["P"][k] == pytest.approx(half.points["P"][i], rel=10 * tol)
        for end in ("left", "right"):
            assert full.points[f"dx_{end}"][k] == pytest.approx(half.points["dx"][i], abs=10 * tol)
    assert np.max(np.abs(full.points["Q"])) <= 10 * tol
    assert np.max(np.abs(full.points["x_p"])) <= 10 * tol
    held = run({**scene, "load": {**scene["load"], "path": scene["load"]["path"][:2],
                                  "indenter": "held"}})
    assert held.points["P"][-1] == pytest.approx(half.points["P"][top], rel=10 * tol)


def _paired(events, tol):
    """(kind, end, dy, P) with a full arch's left and right transition at one point
    (to 100 tol) as one, the half arch's 'both'."""
    out = []
    for e in events:
        k, end = e["kind"], e.get("end")
        if out and out[-1][0] == k and {out[-1][1], end} == {"left", "right"} \
                and abs(out[-1][2] - e["dy"]) <= 100 * tol:
            out[-1] = (k, "both", e["dy"], e["P"])
            continue
        out.append((k, end, e["dy"], e["P"]))
    return out


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_both_ends_of_a_symmetric_full_arch_stick_together(tol):
    """A 134.1 deg arch on friction (mu = 0.069, held indenter; a random sweep's
    scene) unfolds from the start, and at dy = 0.022 both ends' slip reverses
    together. On the full arch the left end stuck first, and the right end's rate,
    at its own root, oriented the path: by round-off the arch snapped from there,
    and the search ended on a lift-off of the left end at tol 1e-6, of the right
    at 1e-9. Now both stick at once, as on the half arch. Independent check: the
    full arch asked for gives the half arch's status and events (its left and
    right at one point taken as one), each at the half arch's dy and P to 10 tol,
    through the push's roll and its snap, up to the search's stick/slip cycle at
    dy = 0.316 (-2), whose round of events before the repeat is round-off's."""
    scene = sc(134.09758032794286, {"support": "friction", "mu": 0.06856406782214852},
               [0.0, 0.5884383719434788, 0.13924168927003572], tol=tol)
    half = run(scene)
    full = run({**scene, "solver": {"tol": tol, "model": "full"}})
    assert half.status == full.status == -2
    for r in (half, full):
        assert "The stick/slip rules cycle at dy = 0.316029" in r.message
    a, b = _paired(half.events, tol), _paired(full.events, tol)
    cycle = next(i for i, e in enumerate(a) if e[0] == "stick_to_slip" and i > 3)
    a, b = a[:cycle], b[:cycle]
    assert [e[:2] for e in a] == [e[:2] for e in b]
    assert [e[0] for e in a] == ["stick_to_slip", "slip_to_stick", "rolling_contact",
                                 "stick_to_slip", "unroll", "slip_to_stick"]
    assert a[1][:2] == ("slip_to_stick", "both") and a[1][2] == pytest.approx(0.02206, abs=1e-5)
    for ea, eb in zip(a, b):
        assert eb[2] == pytest.approx(ea[2], abs=10 * max(tol, 1e-8))
        assert eb[3] == pytest.approx(ea[3], abs=10 * max(tol, 1e-8) * max(1.0, ea[3]))


@pytest.mark.parametrize("tol", [1e-6, 1e-8])
def test_both_ends_of_a_symmetric_full_arch_slip_together_under_a_held_indenter(tol):
    """A 171.8 deg arch on friction (mu = 0.36, held indenter; seed 453 of the
    models sweep) under force control to P = 59.8: at P = 2.863 both ends reach
    their friction limits together. On the full arch the left slipped alone:
    with it slipping, the right end's margin rose, and the rules took that
    asymmetric path of the rate problem (the left end rolled at P = 3.23 and
    snapped). Both ends slipping, the symmetric path, obeys friction too and is
    the half arch's. Now the mirror end slips with its end. Independent check:
    the full arch asked for gives the half arch's events (its left and right at
    one point taken as one) at the half arch's dy and P to 10 tol, through the
    snap's search that ends both runs (-2) where both feet lift at P = 0 (the
    full arch had named only the end located first), and the full arch's state
    at its largest P is symmetric (x_p = 0, the two ends' slides equal)."""
    scene = sc(171.76679438246958, {"support": "friction", "mu": 0.35596600718095417},
               [0.0, 59.80260399743915], control="force", tol=tol)
    half = run(scene)
    full = run({**scene, "solver": {"tol": tol, "model": "full"}})
    assert half.status == full.status == -2
    a, b = _paired(half.events, tol), _paired(full.events, tol)
    assert [e[:2] for e in a] == [e[:2] for e in b] == [
        ("stick_to_slip", "both"), ("rolling_contact", "both"), ("unroll", "both"),
        ("lift_off", "both")]
    assert a[0][3] == pytest.approx(2.863, abs=1e-3)
    for ea, eb in zip(a, b):
        assert eb[2] == pytest.approx(ea[2], abs=10 * tol)
        assert eb[3] == pytest.approx(ea[3], abs=10 * tol * max(1.0, ea[3]))
    k = int(np.argmax(full.points["P"]))
    assert abs(full.points["x_p"][k]) <= 10 * tol
    assert full.points["dx_left"][k] == pytest.approx(full.points["dx_right"][k], abs=10 * tol)


# two held arches on springs that sway (random sweeps' scenes): one pushed through
# its sway's lift-off and snap, one pushed and released nearly to rest
HELD_SWAYS = [
    {"arch": {"phi_deg": 141.15319906700725}, "ends": {"support": "spring", "k": 1.0491703222806144},
     "load": {"path": [0.0, 0.19887433349527744]}},
    {"arch": {"phi_deg": 141.7915598320858}, "ends": {"support": "spring", "k": 0.22909055668064876},
     "load": {"path": [0.0, 0.27455478878344863, 0.0037878002027219152]}}]


@pytest.mark.parametrize("scene", HELD_SWAYS)
def test_both_models_of_a_symmetric_scene_take_the_same_sway(scene):
    """A symmetric scene's sway has two mirror images, and the run takes one by
    convention: where the load point cannot move (a held indenter), the one along
    which the right end's parameter falls. The half arch chooses it from its
    antisymmetric mode, the full arch from its Jacobian's kernel. They chose
    opposite images before: on these two arches on springs the half arch lifted
    the right end and rolled the left, and the full arch (solver.model = "full")
    did the mirror image. Independent check: the two models give the same
    events, ends and all, with dy and P to 10 tol. The full arch's branch point
    lies O(sqrt(eps)) from the half arch's (docs/rules.md, Branch points): here
    3.4e-8 in dy at tol 1e-6."""
    tol = 1e-6
    half, full = (run({**scene, "solver": {"tol": tol, "model": m}}) for m in ("auto", "full"))
    assert half.status == full.status == 0, (half.message, full.message)
    assert half.model.startswith("half_arch") and full.model.startswith("full_arch")
    ends = [(e["kind"], e.get("end")) for e in half.events]
    assert ends == [(e["kind"], e.get("end")) for e in full.events]
    assert ends[0] == ("branch_point", None) and ("lift_off", "right") in ends
    for a, b in zip(half.events, full.events):
        assert a["dy"] == pytest.approx(b["dy"], abs=10 * tol)
        assert a["P"] == pytest.approx(b["P"], abs=10 * tol * max(1.0, b["P"]))


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_both_contacts_of_a_symmetric_full_arch_fold_together_on_the_arclength_protocol(tol):
    """A 164.3 deg friction arch (mu = 0.304; seed 464 of the models sweep) pushed
    under the arclength protocol: its ends slip in, and at dy = 0.0855621 both
    tips come down and their contacts roll, at the point where the rolled
    branch folds back into the tips' own. The half arch folds there, the
    loading undone, and follows the curve back to P = 0, where both feet lift.
    The full arch unrolled one end alone: the other end's slip then reversed
    and stuck, the pair's modes parted, and the transitions went round (-5) at
    every tol. Now a path under the arclength protocol, like a search, goes on
    through the pair's switch with the other end switched too, and the full arch
    asked for gives the half arch's status and events (its left and right at
    one point taken as one), each at the half arch's dy and P to 10 tol."""
    scene = sc(164.3212686720411, {"support": "friction", "mu": 0.3036051090505031},
               [0.0, 0.4820793266488298], protocol="arclength", tol=tol)
    half = run(scene)
    full = run({**scene, "solver": {"tol": tol, "model": "full"}})
    assert half.status == full.status == 1, (half.message, full.message)
    a, b = _paired(half.events, tol), _paired(full.events, tol)
    assert [e[:2] for e in a] == [e[:2] for e in b] == [
        ("stick_to_slip", "both"), ("fold", "both"), ("slip_to_stick", "both"),
        ("stick_to_slip", "both"), ("lift_off", "both")]
    assert a[1][2] == pytest.approx(0.0855621, abs=1e-6)
    for ea, eb in zip(a, b):
        assert eb[2] == pytest.approx(ea[2], abs=10 * tol)
        assert eb[3] == pytest.approx(ea[3], abs=10 * tol * max(1.0, ea[3]))


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_symmetric_full_arch_does_not_step_across_a_neck_that_a_sway_hides(tol):
    """A 120.0 deg friction arch (mu = 0.230, held indenter; seed 472 of the models
    sweep): both ends slip out from the start, and near dy = 0.037 the slip
    speeds up into the knee of P's maximum (dy = 0.0428). A stiffer branch, which
    comes from ends slid far inwards, passes that close. The full arch's step
    went from dy = 0.028 across to it (dy = 0.046), at every tol; along it the
    ends moved back while said to slip out, and the run stopped -2 at 0.146. The
    neck guard reads det [J; t], which on the full arch is the symmetric block's
    times the antisymmetric one's, and across that step both flip. The guard
    now reads the symmetric block too (the half arch's det [J; t]).

    Checked against the half arch (its events, with the full arch's left and
    right at one point as one, at its dy and P to 10 tol, and its end there),
    and against the friction law on the full arch's own rows: an end said to
    slip out never moves in (by more than tol)."""
    scene = sc(119.96411411113174, {"support": "friction", "mu": 0.2302719020571229},
               [0.0, 0.28462167817473194], tol=tol)
    half = run(scene)
    full = run({**scene, "solver": {"tol": tol, "model": "full"}})
    assert half.status == full.status == 0, (half.message, full.message)
    a, b = _paired(half.events, tol), _paired(full.events, tol)
    assert [e[:2] for e in a] == [e[:2] for e in b] == [
        ("stick_to_slip", "both"), ("limit_point", None), ("limit_point", None)]
    for ea, eb in zip(a, b):
        assert eb[2] == pytest.approx(ea[2], abs=10 * tol)
        assert eb[3] == pytest.approx(ea[3], abs=10 * tol * max(1.0, ea[3]))
    assert full.points["P"][-1] == pytest.approx(half.points["P"][-1],
                                                 abs=10 * tol * half.points["P"][-1])
    for end in ("left", "right"):
        dx, state = full.points[f"dx_{end}"], full.points[f"state_{end}"]
        slipping = [i for i in range(1, len(dx)) if state[i] == state[i - 1] == "slip_out"]
        assert slipping and min(dx[i] - dx[i - 1] for i in slipping) >= -tol


def _sway_run(tol):
    return run(sc(138.09812244779468, {"support": "spring", "k": 2.891579003651061},
                  [0.0, 0.3047521929428019, 0.020959164505827826], indenter="free", tol=tol))


@pytest.mark.parametrize("tol", [1e-6, 1e-8])
def test_a_sway_whose_vertex_is_flat_is_followed_the_way_it_goes(tol):
    """A 138.1 deg arch on springs (k = 2.89) under a free indenter (release seed
    516 of the tolerance sweep) sways at dy = 0.036033, where dy along the sway
    grows as its amplitude to the fourth: a step off the vertex has a control
    rate of -4e-8, round-off's sign, at every tol. It was taken for a snap (the
    branch turning back), whose search followed the sway at tol 1e-6 and ended
    where the left foot lifts (-2), but at 1e-8 met the rate's root as a fold
    at the vertex, rejoined the symmetric branch and followed it, unstable, to
    the substrate (2). The way the branch goes is now read where the rate is
    clear of round-off, a little further along.

    Checked: the same events at tol 1e-6, 1e-8 and 1e-9 (dy, P to 100 times
    the looser tol); along the sway the load point's dy never falls (by more
    than tol), so it is a quasi-static path, not a jump; the sway is quartic at
    its vertex (log-log slope of dy - dy* against x_p within 0.3 of 4 over
    x_p in [5e-3, 5e-2]); and the left foot's f_y is zero where it lifts."""
    ref, r = _sway_run(1e-9), _sway_run(tol)
    assert r.status == ref.status == 1, r.message
    assert [(e["kind"], e.get("end")) for e in r.events] == [
        (e["kind"], e.get("end")) for e in ref.events] == [
        ("branch_point", None), ("lift_off", "left")]
    for a, b in zip(r.events, ref.events):
        assert a["dy"] == pytest.approx(b["dy"], abs=100 * tol)
        assert a["P"] == pytest.approx(b["P"], abs=100 * tol * b["P"])
    rows = [row for row in r.points.rows if row["model"] == "full"]
    dy = np.array([row["dy"] for row in rows])
    assert np.all(np.diff(dy) >= -tol)
    x_p = np.array([abs(row["x_p"]) for row in rows])
    near = (x_p >= 5e-3) & (x_p <= 5e-2)
    assert near.sum() >= 3
    slope = np.polyfit(np.log(x_p[near]), np.log(dy[near] - r.events[0]["dy"]), 1)[0]
    assert slope == pytest.approx(4.0, abs=0.3)
    assert abs(rows[-1]["fy_left"]) <= 100 * tol * max(1.0, rows[-1]["P"])


def test_a_probe_off_a_flat_vertex_does_not_step_over_an_end_s_event(monkeypatch):
    """The probe along a flat sway (above) is a corrector step that locates no
    event. Forced here to one long probe (0.7 in scaled arclength), it lands past
    the left foot's lift-off, where f_y = -2.6: taken, the run went on from a
    state that pulls on the substrate and ended at its waypoint (status 0).
    Where an end's or a contact's event changes sign on the way, the step off
    stays as it was (the search then finds the lift-off, -2). Checked: no row
    of the path pulls on the substrate (f_y >= -tol), and the lift-off is found
    where the run at tol 1e-9 finds it, to 100 tol."""
    import elastica_bvp.branch_rules as branch_rules
    tol = 1e-6
    lift = _sway_run(1e-9).events[-1]
    monkeypatch.setattr(branch_rules, "VERTEX_PROBES", (0.7,))
    r = _sway_run(tol)
    assert min(r.points["fy_left"]) >= -tol and min(r.points["fy_right"]) >= -tol
    found = [e for e in r.events if e["kind"] == "lift_off"]
    assert found and found[0]["end"] == "left"
    assert found[0]["dy"] == pytest.approx(lift["dy"], abs=100 * tol)
