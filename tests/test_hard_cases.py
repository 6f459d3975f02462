"""Hard cases stay numerically stable: every run completes with residual <= tol at
every point, or stops with an explicit status and an event that says why. Plus
property-based checks (hypothesis) of mirror symmetry, work balance and the
linear stiffnesses."""
import math
import re

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import simpson

from elastica_bvp import linear, run
from elastica_bvp.elastica.ends_touching import HalfArchEndsTouching
from elastica_bvp.elastica.rod_on_substrate import FullArchRodOnSubstrate
from elastica_bvp.numerics.continuation import (Continuation, ContinuationError, newton,
                                               newton_at_control, tangent)
from elastica_bvp.status import TERMINATION_MESSAGES

NUMERIC = ("dy", "P", "fx", "fy", "dx", "residual", "fx_left", "fx_right", "fy_left",
           "fy_right", "dx_left", "dx_right", "Q", "x_p")


def h(phi_deg):
    p = math.radians(phi_deg)
    return (1 - math.cos(p)) / p


def honest(r, tol):
    """The contract of every run; returns r for further checks."""
    assert r.status in TERMINATION_MESSAGES and r.message
    for c in NUMERIC:
        assert np.all(np.isfinite(r.points[c])), c       # never a silent NaN
    assert np.max(r.points["residual"]) <= tol, np.max(r.points["residual"])
    if r.status == 1:
        assert r.events[-1]["kind"] == "lift_off"
    if r.status == 2:
        assert r.events[-1]["kind"].endswith("_contact")
    # no branch jump: between snaps a quasi-static path moves the control one way per
    # waypoint segment, in steps small against the arch's height
    rows = r.points.rows
    for a, b in zip(rows[1:], rows[2:]):         # from the first step on
        if b.get("landing") or r.scene.protocol == "arclength":
            continue
        assert abs(b["dy"] - a["dy"]) <= 0.3 * r.scene.height + 1e-12
    if r.scene.control == "displacement" and r.scene.protocol == "quasistatic" \
            and len(r.scene.path) == 2:
        assert np.all(np.diff(r.points["dy"]) >= -1e-12)
    return r


def scene(phi_deg, ends, path, tol=1e-8, **extra):
    sc = {"arch": {"phi_deg": phi_deg}, "ends": ends, "load": {"path": list(path)},
          "solver": {"tol": tol}}
    for k, v in extra.items():
        sc.setdefault(k, {}).update(v)
    return sc


@pytest.mark.parametrize("phi_deg", [0.5, 1.0, 5.0])
def test_shallow_arches_in_scaled_variables(phi_deg):
    phi = math.radians(phi_deg)
    for ends in ({"support": "friction", "mu": 0.4}, {"support": "pinned"}):
        honest(run(scene(phi_deg, ends, [0, 0.9 * h(phi_deg)])), 1e-8)
    # in the scaled variables (dy/h, P/K_pin dy) shallow arches are all alike: the slope
    # meets the linear theory as dy -> 0, with a deviation linear in dy/h
    devs = []
    for frac in (1e-3, 1e-4):
        dy = frac * h(phi_deg)
        r = honest(run(scene(phi_deg, {"support": "pinned"}, [0, dy], tol=1e-10)), 1e-10)
        devs.append(r.points["P"][-1] / dy / float(linear.K_pin(phi)) - 1)
    assert abs(devs[1]) < 1e-3
    assert 8 < devs[0] / devs[1] < 12
    ref = run(scene(5.0, {"support": "pinned"}, [0, 1e-3 * h(5.0)], tol=1e-10))
    dev5 = ref.points["P"][-1] / (1e-3 * h(5.0)) / float(linear.K_pin(math.radians(5))) - 1
    assert devs[0] == pytest.approx(dev5, rel=0.01)


def test_phi_c_exactly():
    pc = math.degrees(linear.phi_c())
    for mu in (0.0, 0.1):
        r = honest(run(scene(pc, {"support": "friction", "mu": mu}, [0, 0.3])), 1e-8)
        if r.status == -2:
            # frictionless, the arch sways and an end lifts off: on one foot its tip
            # rises only with the indenter going back up, a fold whose jump lands nowhere
            # on the continued branch (test_lift_off)
            assert ("fold", "lift-off") in [(e["kind"], e.get("at")) for e in r.events]
            continue
        assert r.status in (0, 1, 2)


@pytest.mark.parametrize("phi_deg", [175.0, 179.5])
def test_deep_arches_with_ends_almost_touching(phi_deg):
    # hinges are pressed, and then the rod beside each lies on the substrate: the path
    # completes, every point to tol (pressed hinges)
    r = honest(run(scene(phi_deg, {"support": "pinned"}, [0, 0.3])), 1e-8)
    assert r.status == 0 and [e["kind"] for e in r.events] == ["end_pressed", "lying_contact"]
    assert 0.0 < r.points.rows[-1]["s_contact"] < 1.0 and r.points.rows[-1]["fy"] > 0
    for ends in ({"support": "friction", "mu": 0.2},):
        r = honest(run(scene(phi_deg, ends, [0, 0.3])), 1e-8)
        assert r.status == 2                    # the end region meets the substrate
        ev = r.events[-1]
        gaps = ev["gaps"]
        assert abs(min(gaps.values())) < 1e-6   # located on the contact, not past it
        # the event says where, and the shape (resampled densely) is there
        x, y = r._states[-1][0].shape(r._states[-1][1], 4001)
        w = ev["where"]
        a, b = np.column_stack([x, y])[:-1], np.column_stack([x, y])[1:]
        pt, ab = np.array([w["x"], w["y"]]), b - a
        t = np.clip(((pt - a) * ab).sum(1) / (ab * ab).sum(1), 0, 1)
        near = np.flatnonzero(np.linalg.norm(pt - (a + t[:, None] * ab), axis=1) < 1e-6)
        assert len(near) and ("The arch touches itself: s = " in r.message
                              if ev["kind"] == "self_contact" else r.message.endswith("touch it."))
        if ev["kind"] == "substrate_contact":
            assert abs(w["y"]) < 1e-6
        else:                   # two points of the arch, far apart along it
            assert near.max() - near.min() > len(x) // 2 and abs(w["s"][1] - w["s"][0]) > 1.0


@pytest.mark.parametrize("phi_deg", [110.0, 160.0])
@pytest.mark.parametrize("side", [-1, 1])
def test_mu_on_a_phase_boundary(phi_deg, side):
    phi = math.radians(phi_deg)
    b = abs(float(linear.mu_unfold_pin(phi)))
    r = honest(run(scene(phi_deg, {"support": "friction", "mu": b + side * 1e-8}, [0, 0.3])),
               1e-8)
    first = r.points.rows[1]["state"]
    assert (first == "stuck") == (side > 0)   # above the boundary the ends start stuck


@pytest.mark.parametrize("mu", [0.0, 10.0])
def test_mu_zero_and_ten(mu):
    r = honest(run(scene(110, {"support": "friction", "mu": mu}, [0, 0.6])), 1e-8)
    assert set(r.points["state"][1:]) == ({"sliding_free"} if mu == 0 else {"stuck"})


def test_tolerances_1e4_and_1e10_agree():
    a = honest(run(scene(110, {"support": "friction", "mu": 0.4}, [0, 0.6], tol=1e-4)), 1e-4)
    b = honest(run(scene(110, {"support": "friction", "mu": 0.4}, [0, 0.6], tol=1e-10)), 1e-10)
    sa = [e for e in a.events if e["kind"] == "snap"][0]
    sb = [e for e in b.events if e["kind"] == "snap"][0]
    assert abs(sa["dy_snap"] - sb["dy_snap"]) <= 10 * 1e-4
    # a waypoint just before the snap must not move it (found by the work-precision
    # benchmark: a restart there once took a small friction margin for the cone's edge)
    c = honest(run(scene(110, {"support": "friction", "mu": 0.4}, [0, 0.3, 0.6], tol=1e-4)),
               1e-4)
    sc = [e for e in c.events if e["kind"] == "snap"][0]
    assert abs(sc["dy_snap"] - sb["dy_snap"]) <= 10 * 1e-4


def test_indentation_to_within_1e3_of_the_substrate():
    for ends in ({"support": "pinned"}, {"support": "friction", "mu": 0.2}):
        r = honest(run(scene(110, ends, [0, h(110) - 1e-3])), 1e-8)
        assert r.status == 0 and r.points["dy"][-1] == pytest.approx(h(110) - 1e-3, abs=1e-9)


def test_folding_self_contact_is_located():
    r = honest(run(scene(150, {"support": "frictionless"}, [0, 0.3],
                         solver={"follow": "symmetric"})), 1e-8)
    # the ends slide in; the ends' gap and the end region's clearance close together:
    # the end rolls and its tip meets its mirror image at once, and the touching
    # ends are followed to the end of the path (tests/test_folding.py checks them)
    kinds = [e["kind"] for e in r.events]
    assert kinds == ["branch_point", "rolling_contact", "self_contact"] and r.status == 0
    roll, ev = r.events[1:]
    assert ev["dy"] == pytest.approx(roll["dy"], abs=1e-6)
    assert abs(ev["gaps"]["self"]) < 1e-6 and ev["followed"]
    assert ev["dx"] < -0.05                                  # it got there by folding
    assert min(r.points["N_tips"][r.points["dy"] > ev["dy"] + 1e-6]) > 0


def test_snap_landing_near_another_fold_is_admissible():
    """mu just above the unfolding boundary: the stuck branch dips below mu and comes
    back, the slip that follows folds right away; the landing must still satisfy
    |fx/fy| = mu with the ends moving outward."""
    mu = float(linear.mu_unfold_pin(math.radians(110))) + 1e-3
    r = honest(run(scene(110, {"support": "friction", "mu": mu}, [0, 0.5])), 1e-8)
    snaps = [e for e in r.events if e["kind"] == "snap"]
    assert len(snaps) == 1
    land = [row for row in r.points.rows if row.get("landing")][0]
    assert abs(abs(land["fx"] / land["fy"]) - mu) < 1e-7
    after = r.points["dx"][r.points["dy"] > snaps[0]["dy_snap"] + 1e-9]
    assert np.all(np.diff(after) > 0)


def test_deterministic_output():
    a = run(scene(110, {"support": "friction", "mu": 0.4}, [0, 0.5]))
    b = run(scene(110, {"support": "friction", "mu": 0.4}, [0, 0.5]))
    assert a.points.columns == b.points.columns and a.events == b.events
    for c in a.points.columns:
        x, y = a.points[c], b.points[c]
        assert np.array_equal(x, y, equal_nan=True) if x.dtype != object else list(x) == list(y)


# -- properties ---------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(phi=st.floats(0.01, math.radians(141)), frac=st.floats(0.0, 1.0))
def test_K_pin_bounds_K_plus_and_K_plus_grows_with_mu(phi, frac):
    b = float(linear.mu_unfold_pin(phi))
    mu = frac * b
    Kp = float(linear.K_plus(phi, mu))
    assert Kp <= float(linear.K_pin(phi)) * (1 + 1e-12)
    assert float(linear.K_plus(phi, 0.5 * mu)) <= Kp * (1 + 1e-12)


@pytest.mark.parametrize("phi_deg,mu", [(110, None), (110, 0.2), (80, 0.2)])
def test_work_balance(phi_deg, mu):
    """int P d(dy) = change of bending energy + friction dissipation 2 mu int fy d(dx)."""
    ends = {"support": "pinned"} if mu is None else {"support": "friction", "mu": mu}
    assert mu is None or linear.phase(math.radians(phi_deg), mu) == "unfolding"
    wp = list(np.linspace(0, 0.4 * h(phi_deg), 41))
    r = honest(run(scene(phi_deg, ends, wp, tol=1e-10)), 1e-10)
    assert not any(e["kind"] in ("snap", "slip_to_stick") for e in r.events)
    idx, seen = [], set()
    for i, d in enumerate(r.points["dy"]):
        k = int(np.argmin(np.abs(np.array(wp) - d)))
        if abs(wp[k] - d) < 1e-8 and k not in seen:
            seen.add(k)
            idx.append(i)
    assert len(idx) == len(wp)
    dy, P = r.points["dy"][idx], r.points["P"][idx]
    E = r.energies()[idx]
    W = simpson(P, x=dy)
    D = 0.0 if mu is None else 2 * mu * simpson(r.points["fy"][idx], x=r.points["dx"][idx])
    assert W == pytest.approx(E[-1] - E[0] + D, rel=1e-5)


def _loose(phi, path, tol, ends=None, **load):
    return {"arch": {"phi_deg": phi}, "ends": ends or {"support": "frictionless"},
            "load": {"path": path, "indenter": "free", **load}, "solver": {"tol": tol}}


def _first_branch_point(sc):
    r = run(sc)
    return next(e for e in r.events if e["kind"] == "branch_point"), r


def test_frictionless_ends_under_a_free_indenter_sway_where_soft_springs_tend_to():
    """Frictionless ends under a free indenter: nothing holds the arch sideways,
    and on the half arch the free indenter's row (Q = 0) was the ends' own
    (f_x = 0) again. Its antisymmetric determinant was zero at every state (the
    rigid slide), so a 150 deg arch's sway at dy = 0.0166 went unseen and the
    run went on along the symmetric branch (found in session 42). The slide is
    now fixed by holding the load point, Q = 0 following from the balance.
    Checked against ends on springs of k = 1e-4 and 2e-4, whose equations hold
    the slide themselves: their branch points, extrapolated to k = 0 (the
    remainder is O(k^2), 1e-11 here), are the frictionless arch's to 10 tol;
    the full arch, by its bordered determinant, finds the same point."""
    tol = 1e-9
    sc = _loose(150.0, [0.0, 0.03], tol)
    bp, r = _first_branch_point(sc)
    assert r.model.startswith("half_arch")
    assert any("rigid slide" in x for x in r.effects["included"])
    near = [_first_branch_point({**sc, "ends": {"support": "spring", "k": k}})[0]
            for k in (1e-4, 2e-4)]
    for q in ("dy", "P"):
        assert 2 * near[0][q] - near[1][q] == pytest.approx(bp[q], abs=10 * tol * max(1.0, bp[q]))
    full, _ = _first_branch_point({**sc, "solver": {"tol": tol, "model": "full"}})
    assert full["dy"] == pytest.approx(bp["dy"], abs=10 * tol)
    assert full["P"] == pytest.approx(bp["P"], abs=10 * tol * bp["P"])


def test_no_horizontal_restraint_is_fixed_by_holding_the_load_point():
    """Off centre, frictionless ends under a free indenter (refused before
    session 42: the full arch's Jacobian had the rigid slide as a null
    direction): the load point is held where it starts, and Q = 0 follows from
    the arch's horizontal balance, to round-off. Checked: P at the waypoint is
    the limit of ends on springs as k -> 0 (2 P(k) - P(2k), k = 1e-4, to 10
    tol); the held indenter, which is then the same problem, gives the same
    events and P, on one foot too (a 150 deg arch lifts an end and snaps)."""
    tol = 1e-9
    sc = _loose(100.0, [0.0, 0.5], tol, offset=0.1)
    r = run(sc)
    assert r.status == 0, r.message
    assert np.max(np.abs(r.points["Q"])) <= tol
    assert np.ptp(r.points["x_p"]) <= tol     # the gauge, held to the corrector's tol
    P = [run({**sc, "ends": {"support": "spring", "k": k}}).points["P"][-1] for k in (1e-4, 2e-4)]
    assert 2 * P[0] - P[1] == pytest.approx(r.points["P"][-1], abs=10 * tol * r.points["P"][-1])
    deep = _loose(150.0, [0.0, 0.5], 1e-8, offset=0.1)
    free, held = run(deep), run({**deep, "load": {**deep["load"], "indenter": "held"}})
    kinds = [(e["kind"], e.get("end")) for e in free.events]
    assert ("lift_off", "left") in kinds and any(k == "fold" for k, _ in kinds)
    assert kinds == [(e["kind"], e.get("end")) for e in held.events]
    assert free.status == held.status
    for a, b in zip(free.events, held.events):
        assert a["dy"] == pytest.approx(b["dy"], abs=1e-7)
        assert a["P"] == pytest.approx(b["P"], abs=1e-7 * max(1.0, b["P"]))


def _hanging(method, path):
    return scene(60, {"support": "clamped"}, path,
                 load={"control": "force"}, contact={"substrate": False, "self": False},
                 solver={"follow": "symmetric", "method": method})


def test_large_forces_collocation_takes_over():
    """A clamped arch pushed through (no substrate) until it hangs in tension, P = 150:
    shooting amplifies errors ~exp(sqrt(f)) there, so "auto" hands over to collocation;
    it agrees with a collocation-only run, and every point's independent re-check
    (multiple shooting over the mesh for collocation points) is within tol."""
    auto, coll = run(_hanging("auto", [0, 100, 150])), run(_hanging("collocation", [0, 100, 150]))
    assert auto.status == coll.status == 0
    assert "method_switch" in [e["kind"] for e in auto.events]
    assert auto.points["method"][-1] == "collocation"
    assert auto.points["dy"][-1] == pytest.approx(coll.points["dy"][-1], abs=10 * 1e-8)
    assert np.max(auto.points["residual"]) <= 1e-8
    assert np.max(coll.points["residual"]) <= 1e-8
    assert np.nanmax(coll.points["mesh_rms"]) <= 1e-8


def test_integrated_shots_that_cannot_reach_tol_stop_the_run_and_say_why():
    """The hanging clamped arch at tol 1e-10 under solver.method = "shooting" (no
    hand-over) with every shot integrated: near P ~ 78 a shot's error, amplified some
    2e3-fold along the rod, stays above 0.1 tol even at DOP853's floor (rtol 3e-14).
    The run stops there (-1) and says why, and every point it kept is within tol.
    Closed-form shots, which carry no integration error, reach the same state (dy to
    10 tol at the same P) and go on to P = 100."""
    tol = 1e-10
    sc = _hanging("shooting", [0, 100])
    sc["solver"].update(tol=tol, shots="integrate")
    a = run(sc)
    assert a.status == -1 and "Why: the shooting cannot reach tol here" in a.message
    amp = float(re.search(r"amplify it ([0-9.e+]+)-fold", a.message).group(1))
    assert amp > 100          # beyond tol / rtol: the tight re-shot is asked for
    assert np.max(a.points["residual"]) <= tol
    P_last, dy_last = a.points["P"][-1], a.points["dy"][-1]
    assert 50 < P_last < 100
    sc = _hanging("shooting", [0, P_last, 100])
    sc["solver"]["tol"] = tol
    b = run(sc)
    assert b.status == 0 and np.max(b.points["residual"]) <= tol
    # the waypoint P_last, reached to the round-off of the control's scale
    at = min(b.points.rows, key=lambda r: abs(r["P"] - P_last))
    assert at["P"] == pytest.approx(P_last, rel=1e-13)
    assert at["dy"] == pytest.approx(dy_last, abs=10 * tol)


def test_integrated_shots_go_a_decade_tighter_where_the_first_tight_one_falls_short():
    """A 164.5 deg clamped arch pushed off-centre (e/R = 0.64) under a free
    indenter on integrated shots, at tol 1e-6 (variant sweep, seed 335). Its right
    rod is held on the substrate, a model whose pieces of rod are shot whole, and
    near P = 102 a shot amplifies its error 1.2e3-fold. The tight re-shot's error,
    estimated by scaling the first shot's with rtol, came to 1.0e-7 against the
    0.1 tol it must be below, and every shot there was refused: the run stalled
    (-1) where tol 1e-9 went on. Now the shot goes a decade tighter, its error
    estimated from the two tight shots, and the run reaches its waypoint.
    Independent check: closed-form shots, which carry no integration error, give
    the same events and the same P at the waypoint, to 10 tol."""
    scene = {"arch": {"phi_deg": 164.47592056511672}, "ends": {"support": "clamped"},
             "load": {"path": [0.0, 0.5216130408381171], "offset": 0.6410119488856896,
                      "indenter": "free"}}
    tol = 1e-6
    runs = {shots: run({**scene, "solver": {"tol": tol, "shots": shots}})
            for shots in ("integrate", "closed")}
    for r in runs.values():
        assert r.status == 0, r.message
        assert np.max(r.points["residual"]) <= tol
    a, b = runs["integrate"], runs["closed"]
    assert a.points["P"][-1] > 100
    assert a.points["P"][-1] == pytest.approx(b.points["P"][-1], rel=10 * tol)
    assert [(e["kind"], e.get("end")) for e in a.events] == \
        [(e["kind"], e.get("end")) for e in b.events]
    for e, f in zip(a.events, b.events):
        assert e["dy"] == pytest.approx(f["dy"], abs=10 * tol)


@pytest.mark.parametrize("tol", [1e-6, pytest.param(1e-8, marks=pytest.mark.slow)])
def test_off_centre_hanging_arch_multiple_shooting_and_collocation_agree(tol):
    """The hanging clamped arch pushed off-centre (e/R = 0.2, the full arch) to
    P = 150 under force control: shooting in pieces (multiple shooting from
    P ~ 92) and collocation on both rods at once agree on dy at P = 100 and 150
    to 10 tol, and every point of both is within tol on its re-check. At tol
    1e-6 the clamped end's integrated shot used to be 1.7e-6 off in kappa there:
    its amplification was measured in the end's unknown only, 81-fold, where a
    change of the clamp's angle is amplified 650-fold (arch.shot_amplification)."""
    def hanging(method):
        return run(scene(60, {"support": "clamped"}, [0, 100, 150],
                         load={"control": "force", "offset": 0.2},
                         contact={"substrate": False, "self": False},
                         solver={"method": method, "tol": tol}))
    auto, coll = hanging("auto"), hanging("collocation")
    assert auto.status == coll.status == 0, (auto.message, coll.message)
    assert "multiple shooting" in set(auto.points["method"])
    assert set(coll.points["method"]) == {"collocation"}
    for r in (auto, coll):
        assert np.max(r.points["residual"]) <= tol, r.message
    for w in (100.0, 150.0):
        (a,) = [row["dy"] for row in auto.points.rows if abs(row["P"] - w) < 1e-9 * w]
        (c,) = [row["dy"] for row in coll.points.rows if abs(row["P"] - w) < 1e-9 * w]
        assert c == pytest.approx(a, abs=10 * tol)


def test_collocation_recheck_detects_a_wrong_solution():
    """The multiple-shooting check is not a restatement of solve_bvp's own residual:
    a collocation solution perturbed by 1e-6 in kappa reads ~1e-6 or more."""
    from elastica_bvp.numerics.collocation import defect
    res = run(_hanging("collocation", [0, 20]))
    prob, u = res._states[-1]
    sol = prob.corrector.solution_at(u)
    assert defect(prob._fun, sol, sol.p) <= 1e-8
    y = sol.y.copy()
    y[1, len(sol.x) // 2:] += 1e-6
    bad = type("Sol", (), {"x": sol.x, "y": y})
    assert defect(prob._fun, bad, sol.p) >= 1e-7


@pytest.mark.slow
def test_very_large_forces_stay_within_tol():
    """P = 600, where single shooting's re-check read 8e-3: every point within tol."""
    res = run(_hanging("auto", [0, 300, 600]))
    assert res.status == 0
    assert np.max(res.points["residual"]) <= 1e-8


def test_free_indenter_with_both_ends_slipping_is_a_rigid_mode():
    """Off-centre, free indenter (Q = 0): both ends share one horizontal force, so
    both can be at their friction limits only under equal loads, and then nothing
    holds the arch horizontally.

    * At the stress-free start of a 70.5 deg arch (mu = 0.76, below its unfolding
      limit) only the far end, the less loaded one, slips; the near end stays in
      its cone. (The one-end-at-a-time rule once set both slipping here: -4.)
    * Phi = 94.3, mu = 0.724, e/R = -0.184: the near (left) end slips first, at
      dy ~ 0.25, and the snap it starts brings the far end to its limit too. The
      path on is a rigid sideways slide at fixed load, with no landing: the run
      stops there (-2) and says why, where it used to slide the arch 32 L sideways
      over 331 rows before giving up. Checked from statics, not from the driver:
      at the stop both ends are on their cones under equal loads."""
    r = run({"arch": {"phi_deg": 70.5}, "ends": {"support": "friction", "mu": 0.76},
             "load": {"path": [0.0, 0.2], "offset": -0.063, "indenter": "free"}})
    assert r.status == 0, r.message
    assert [(e["kind"], e["end"]) for e in r.events] == [("stick_to_slip", "right")]
    assert np.all(np.abs(r.points["fx_left"][1:]) < 0.76 * r.points["fy_left"][1:])

    mu = 0.724
    r = run({"arch": {"phi_deg": 94.3}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": [0.0, 0.4], "offset": -0.184, "indenter": "free"}})
    assert r.status == -2 and "rigid sideways slide" in r.message
    assert "holds nothing horizontally" in r.message
    assert [(e["kind"], e["end"], e.get("during")) for e in r.events] == [
        ("stick_to_slip", "left", None), ("stick_to_slip", "right", "snap")]
    jump = r.unstable[-1].rows
    assert len(jump) < 50
    stop = jump[-1]
    f = max(stop["fy_left"], stop["fy_right"])
    assert stop["fy_left"] == pytest.approx(stop["fy_right"], abs=100 * 1e-8 * f)
    for end in ("left", "right"):
        assert abs(stop[f"fx_{end}"]) == pytest.approx(mu * stop[f"fy_{end}"], abs=100 * 1e-8 * f)


def assert_on_both_cones(r, stop, mu, tol, equal_loads=True):
    """Both ends on their friction cones at the stop row (and under equal loads),
    to 100 tol of the larger end load, or to the bracket the last event was
    located within where it says one (next to a singular point the corrector
    fails: at tol 1e-9 over 5e-7 to 1.3e-6 of scaled arclength)."""
    f = max(stop["fy_left"], stop["fy_right"])
    within = r.events[-1].get("located_within", {}).get("scaled_arclength", 0.0)
    err = 100 * max(tol, within) * f
    if equal_loads:
        assert stop["fy_left"] == pytest.approx(stop["fy_right"], abs=err)
    for end in ("left", "right"):
        assert abs(stop[f"fx_{end}"]) == pytest.approx(mu * stop[f"fy_{end}"], abs=err)


@pytest.mark.parametrize("tol", [1e-6, 1e-8, 1e-9])
def test_a_friction_limit_met_at_a_branch_point_is_taken_first(tol):
    """97.3 deg, mu = 0.543, centred, free indenter (the "all" sweep's seed 31): the
    arch sways, its left end slips, and the right end reaches its friction limit
    where the bordered determinant changes sign too: with both ends slipping
    under a free indenter the path has no regular continuation. Which event was
    located first was round-off's choice: the friction limit (the run stops, -4,
    and says why) or a branch point (a snap whose search ends in a rigid slide,
    -2), by tol. The end's own transition now goes first at one point, at every
    tol. Checked from statics: at the stop both ends are on their cones, to tol,
    or to the bracket the right end's limit was located within where it says
    one (``located_within``: next to the singular point the corrector fails, at
    tol 1e-9 over 5e-7 of scaled arclength with some CPUs' BLAS kernels)."""
    mu = 0.5430253368238964
    r = run({"arch": {"phi_deg": 97.30319414993893}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": [0.0, 0.17512957541486218, 0.07071824839377841],
                      "indenter": "free"}, "solver": {"tol": tol}})
    assert r.status == -4 and "holds nothing horizontally" in r.message, r.message
    assert [(e["kind"], e.get("end")) for e in r.events] == [
        ("branch_point", None), ("stick_to_slip", "left"), ("stick_to_slip", "right")]
    assert_on_both_cones(r, r.points.rows[-1], mu, tol, equal_loads=False)


def _root_on_grid(f, lams):
    """The root of f between the two grid points where it changes sign, by a
    secant (f is smooth there: the error is O(h^2))."""
    vals = [f(lam) for lam in lams]
    k = next(k for k in range(len(vals) - 1) if np.sign(vals[k]) != np.sign(vals[k + 1]))
    return lams[k] - vals[k] * (lams[k + 1] - lams[k]) / (vals[k + 1] - vals[k])


def test_a_friction_limit_a_collocated_branch_point_falls_short_of_is_taken_too():
    """96.6 deg, mu = 0.590, centred, free indenter, collocated at tol 1e-8
    (models seed 468): as above, the arch sways, its left end slips, and the
    right end's friction limit lies where the bordered determinant changes sign.
    By collocation the branch point was located 2.5e-7 in dy (25 tol) short of
    the limit, so the limit had not fired with it: the half arch's run (full
    since its sway) searched on from the branch point as from a sway and ended
    in a rigid slide (-2), the full arch asked for stopped on its path (-4).
    The limit within 100 tol of a branch point of this kind is now taken there.

    Checked against shooting: on the one-slip path (left slipping, right stuck)
    the determinant at fixed control and the right end's margin have one root,
    to tol, and the collocated stop lies within sqrt(tol) of it (a singular
    point moved by a residual of O(tol) moves by O(sqrt(tol))). Both models stop
    -4 with the same events, to 10 tol (the stop, singular, to sqrt(tol)); at
    the stop both ends are on their cones."""
    mu, tol = 0.5902630774224734, 1e-8
    scene = {"arch": {"phi_deg": 96.64644714199117}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": [0.0, 0.33139136869308444, 0.11293670771711961],
                      "indenter": "free"}, "solver": {"tol": tol}}
    ref = run(scene)                                      # by shooting
    lim = ref.events[-1]["dy"]
    p, u = [st for st in ref._states if st[0].modes == {"left": "slip_out", "right": "stuck"}
            and st[1][-1] < lim - 1e-5][-1]
    # a grid about the limit, off its root (where the one-slip system is singular)
    lams = lim + (np.arange(-5, 6) + 0.37) * 1e-6
    guess, states = u, []
    for lam in lams:
        guess = newton_at_control(p, guess, lam, tol)[0]
        states.append(guess)
    margin = {lam: mu * p.observe(v)["fy_right"] + p.observe(v)["fx_right"]
              for lam, v in zip(lams, states)}
    det = {lam: p.state_det(v) for lam, v in zip(lams, states)}
    at_limit = _root_on_grid(margin.get, lams)
    assert _root_on_grid(det.get, lams) == pytest.approx(at_limit, abs=10 * tol)
    runs = []
    for model in ("half", "full"):
        r = run({**scene, "solver": {"tol": tol, "method": "collocation", "model": model}})
        assert r.status == -4 and "holds nothing horizontally" in r.message, r.message
        assert [(e["kind"], e.get("end")) for e in r.events] == [
            ("branch_point", None), ("stick_to_slip", "left"), ("stick_to_slip", "right")]
        assert r.events[-1]["dy"] == pytest.approx(at_limit, abs=np.sqrt(tol))
        assert_on_both_cones(r, r.points.rows[-1], mu, tol)
        runs.append(r.events)
    for k, (eh, ef) in enumerate(zip(*runs)):
        # the stop is a singular point: there a state is known to O(sqrt(tol))
        # (the two models' stops were 1.6e-6 apart in P with SkylakeX kernels)
        err = np.sqrt(tol) if k == len(runs[0]) - 1 else 10 * tol
        assert eh["dy"] == pytest.approx(ef["dy"], abs=err)
        assert eh["P"] == pytest.approx(ef["P"], abs=err * max(1.0, abs(ef["P"])))


@pytest.mark.parametrize("protocol", ["quasistatic", "arclength"])
def test_both_ends_at_their_limits_at_a_singular_point_stop_there_at_every_tol(protocol):
    """88.6 deg, mu = 0.71, centred, free indenter (variant tolerance sweep, seed
    196): the arch sways, its left end slips, and at dy = 0.13765 the right end
    reaches its limit too. Every mode set is singular there (the left end
    slipping, the right stuck: smallest singular value 1e-8 of the largest), and
    with both slipping the solver's tangent raised or not by round-off. Under the
    arclength protocol at tol 1e-6 it did not, and the rules went back down a
    stuck branch to a second such point at dy = 0.008. Now, with both ends
    slipping at a point singular to tol, the run stops there (-4), at every tol
    and under either protocol, and says why. Checked from statics: both ends on
    their cones under equal loads at the stop, to tol or to the bracket its
    event was located within, and the stop's dy the same at both tols."""
    mu = 0.7057425445405213
    stops = []
    for tol in (1e-6, 1e-9):
        r = run({"arch": {"phi_deg": 88.5704472814919}, "ends": {"support": "friction", "mu": mu},
                 "load": {"path": [0.0, 0.39978096944346364], "indenter": "free",
                          "protocol": protocol}, "solver": {"tol": tol}})
        assert r.status == -4 and "holds nothing horizontally" in r.message, r.message
        assert [(e["kind"], e.get("end")) for e in r.events] == [
            ("branch_point", None), ("stick_to_slip", "left"), ("stick_to_slip", "right")]
        stop = r.points.rows[-1]
        assert_on_both_cones(r, stop, mu, tol)
        within = r.events[-1].get("located_within", {}).get("scaled_arclength", 0.0)
        p, u = r._states[-1]
        _, J = p.residual_jacobian(u)
        sv = np.linalg.svd(J * p.scale / np.asarray(p.residual_scale)[:, None],
                           compute_uv=False)
        assert sv[-1] < 1e-5 * sv[0]
        stops.append((stop["dy"], within))
    (dy6, w6), (dy9, w9) = stops
    assert dy6 == pytest.approx(dy9, abs=100 * max(1e-6, w6, w9))


def _rate(p, v, t, name):
    """The rate of an observable of p at v along the tangent t (scaled)."""
    return float(p.gradient(v, name) @ (t * p.scale))


@pytest.mark.parametrize("tol", [1e-7, 1e-8, 1e-9])
def test_a_rigid_slide_whose_tangent_is_singular_is_said_as_one(tol):
    """95.4 deg, mu = 0.82, centred, free indenter (the "all" sweep's seed 7): the
    arch sways, its right end rolls, the left slips, and past the right end's unroll
    the snap's search brings both ends to their limits, where under the free
    indenter the two friction forces balance only at equal loads. There the
    tangent itself can be singular (not only a rigid slide): the run used to stop
    with -4, "after the last point" of the path, naming neither the search nor the
    slide. It now says what the slide says (-2): checked on the search's last
    state, both ends on their cones' edges under equal loads.

    Sticking the left end there gives a path that is singular too (its scaled
    Jacobian's smallest singular value 3e-8 of its largest), so which way that
    path went was round-off's: by tol and by BLAS kernel the search stuck the left
    end and stalled (-1), or stuck the ends by turns some 50 times and stopped
    with -4, or slid. It slides at every tol now."""
    mu = 0.8205690579156569
    r = run({"arch": {"phi_deg": 95.35310381543249}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": [0.0, 0.4593531923709057, 0.12357511274163929],
                      "indenter": "free"}, "solver": {"tol": tol}})
    assert r.status == -2 and "rigid sideways slide" in r.message, r.message
    assert "holds nothing horizontally" in r.message
    assert "Sticking the other end gives a singular path there too" in r.message
    assert [e["kind"] for e in r.events if e.get("during") == "snap"] == ["stick_to_slip"]
    assert_on_both_cones(r, r.unstable[-1].rows[-1], mu, tol)
    assert max(r.points["residual"]) <= tol


def test_a_held_end_that_would_stay_on_its_cone_s_edge_is_no_way_on():
    """93.8 deg, mu = 0.71, centred, free indenter, collocated at tol 1e-9 (variant
    tolerance sweep, seed 175): a snap's search from the symmetric branch point
    brings the right end to its limit while the left slips. Sticking the left
    end gives a regular path that obeys friction, but along it the left end's
    margin rises at 8e-10 (round-off): the path runs along the states with both
    ends at their limits. Taken, it stuck the ends by turns some 60 times, each
    turn decided by rates below 3e-9, down to P = 6.2. It is no way on now, and
    the search ends in the slide (-2), saying why. Checked from statics: at the
    stop both ends on their cones under equal loads, to tol or its bracket.

    Which comes first at this point, the right end's limit on the path or the
    branch point the search starts from, is round-off's (the family said in the
    README): with other BLAS kernels the run stops on the path (-4), both ends
    slipping. Either way no end sticks by turns."""
    mu, tol = 0.7056122620120254, 1e-9
    r = run({"arch": {"phi_deg": 93.8416474644323}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": [0.0, 0.45632647910236734], "indenter": "free"},
             "solver": {"tol": tol, "method": "collocation"}})
    assert not [e for e in r.events if e["kind"] == "slip_to_stick"]
    assert [e["end"] for e in r.events if e["kind"] == "stick_to_slip"] == ["left", "right"]
    assert "holds nothing horizontally" in r.message
    if r.status == -4:              # the right end's limit met on the path
        stop = r.points.rows[-1]
    else:
        assert r.status == -2 and "rigid sideways slide" in r.message, r.message
        assert "stays on its cone's edge" in r.message
        stop = r.unstable[-1].rows[-1]
    assert_on_both_cones(r, stop, mu, tol)


def test_a_singular_tangent_on_a_snap_s_search_says_where_it_was_met(monkeypatch):
    """A singular tangent met on a snap's search, off the path, stops the run (-4)
    with the search's control and the dy on its unstable branch where it was met,
    besides the path's last point. Forced here on the main job's snap (110 deg,
    mu = 0.4), at the search's landing test."""
    import elastica_bvp.snap_search as snap_search

    def singular(*args):
        raise np.linalg.LinAlgError("Singular matrix")
    monkeypatch.setattr(snap_search.SnapSearch, "_inadmissible", singular)
    r = run({"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
             "load": {"path": [0.0, 0.4]}})
    assert r.status == -4
    jump = r.unstable[-1].rows
    lam = r.points["dy"][-1]            # the snap's start is the path's last point
    assert f"snap from control {lam:.6g}, at dy = {jump[-1]['dy']:.6g}" in r.message
    assert jump[-1]["dy"] == pytest.approx(lam, abs=1e-6)   # at its landing's crossing
    assert f"After the last point, dy = {lam:.6g}." in r.message


def test_a_corrector_stall_on_a_snap_s_search_says_where_it_was_met(monkeypatch):
    """As the singular tangent above, a corrector stall (-1) met on a snap's search:
    its message names the search's control (the snap's start, dy = 0.3206 on the
    main job's arch) besides the stall. Forced here at the search's first step."""
    import elastica_bvp.snap_search as snap_search

    def stalls(*args, **kwargs):
        raise ContinuationError("the corrector does not converge (made by the test)")
    monkeypatch.setattr(snap_search.SnapSearch, "_search_step", stalls)
    r = run({"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
             "load": {"path": [0.0, 0.4]}})
    assert r.status == -1 and r.message.startswith(TERMINATION_MESSAGES[-1])
    lam = r.points["dy"][-1]            # the snap's start is the path's last point
    assert f"It was met on the search for the landing of the snap from control {lam:.6g}" \
        in r.message


def test_a_rolled_contact_s_return_to_its_tip_that_the_push_cannot_pass_is_a_fold():
    """Off-centre (e/R = 0.077), free indenter, mu = 0.4: the far (left) end rolls
    while stuck, the near end slips out, and at dy ~ 0.3985 the far end's contact
    rolls back to its tip just as the tip's own path would land again. Checked
    here from the models' own tangents, independently of the driver's rules: no
    combination of the far end's geometry (tip or rolling) and the near end's mode
    (slipping or stuck) continues the path to larger dy with its own one-sided
    conditions met; at its tip, with the loading undone, the far end turns back
    above the substrate in either mode. So the rolled branch and the tip's branch
    join there as the two halves of a fold do, and the run reports a fold (it
    used to stop at the cycle of the two transitions, -5). But along the tip's
    branch back the near end would slide back if it slipped and leave its cone
    if it stuck: no mode set obeys friction there either, and the fold says so
    (obeys_friction false). The snap's search along that branch ends in a rigid
    sideways slide at the far end's limit, with both ends slipping under the free
    indenter: -2, with its reason (the chain takes it on, test_full_arch)."""
    from elastica_bvp.numerics.continuation import tangent
    mu = 0.4
    r = run({"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": [0.0, 0.6], "offset": 0.077, "indenter": "free"}})
    assert r.status == -2 and "rigid sideways slide" in r.message, r.message
    assert [e["kind"] for e in r.events if "during" not in e] == [
        "rolling_contact", "stick_to_slip", "fold"]
    fold = r.events[2]
    assert fold["end"] == "left" and fold["at"] == "contact's unroll"
    assert fold["obeys_friction"] is False
    assert len(r.points["dy"]) < 100
    rolled, u = r._states[-1]
    assert "left" in rolled.rolling_ends and rolled.observe(u)["dy"] == fold["dy"]
    assert rolled.unroll_margin(u, "left") == pytest.approx(0.0, abs=1e-8)
    obs = rolled.observe(u)
    assert math.isclose(-obs["fx_right"], mu * obs["fy_right"], rel_tol=1e-6)  # on its cone
    tip, v = rolled.switch_rolling(u, "left")

    def unit_tangent(p, w, modes_right, sign):
        if modes_right == "stuck":
            p = p.with_modes({"right": "stuck"}, {"right": obs["dx_right"]})
        hint = np.zeros(len(w))
        hint[-1] = sign
        t = tangent(p, w, hint / p.scale)
        assert t[-1] * sign > 0
        return p, t

    forward = []
    for p0, w in ((rolled, u), (tip, v)):
        for right in ("slip_out", "stuck"):
            p, t = unit_tangent(p0, w, right, 1.0)
            # unknown 3 is the left end's theta_end at a tip (it must fall below pi:
            # the tip lifts) and the loaded length when rolling (it must shrink: the
            # rod beyond the contact must not run out), so both need t[3] <= 0
            geometry_ok = t[3] <= 0
            friction_ok = (_rate(p, w, t, "dx_right") >= 0 if right == "slip_out"
                           else mu * _rate(p, w, t, "fy_right") + _rate(p, w, t, "fx_right") >= 0)
            forward.append(geometry_ok and friction_ok)
    assert not any(forward)
    # the fold's other half: at its tip, the loading undone, the tip lifts in either
    # mode of the near end; slipping, it would slide back, stuck, leave its cone
    p, t = unit_tangent(tip, v, "slip_out", -1.0)
    assert t[3] < 0 and _rate(p, v, t, "dx_right") < 0
    p, t = unit_tangent(tip, v, "stuck", -1.0)
    assert t[3] < 0 and mu * _rate(p, v, t, "fy_right") + _rate(p, v, t, "fx_right") < 0
    # the snap's search takes the tip's branch back (its first step)
    jump = r.unstable[-1].rows
    assert jump[0]["dy"] == fold["dy"] and jump[1]["dy"] < fold["dy"]
    assert jump[1]["state_left"] == "stuck" and "s_contact_left" not in jump[1]


def test_a_joint_route_without_landing_falls_back_to_the_sequential_one():
    """Held indenter, 112 deg, mu = 0.42, e/R = 0.171 (off-centre sweep, seed 4).
    At the near end's limit no mode pair continues the loading. The joint rule's
    unstable route (far end sticks, near end slips) runs into a stick/slip cycle
    in its jump; the one-end-at-a-time route lands, with both ends slipping. The
    snap says which route it took and that this path does not obey friction
    everywhere; its landing is an admissible equilibrium at the snap's dy."""
    tol, mu = 1e-8, 0.42044150418320403
    r = honest(run({"arch": {"phi_deg": 112.08734562019964},
                    "ends": {"support": "friction", "mu": mu},
                    "load": {"path": [0.0, 0.491], "offset": 0.17104076663216294,
                             "indenter": "held"}, "solver": {"tol": tol}}), tol)
    assert r.status == 0, r.message
    snaps = [e for e in r.events if e["kind"] == "snap"]
    assert [s["ends_slipping"] for s in snaps] == [["left"], ["left", "right"]]
    assert snaps[1]["route"].startswith("sequential, the joint route found no landing")
    assert snaps[1]["path_obeys_friction"] is False
    land = [row for row in r.points.rows if row.get("landing")][-1]
    assert land["dy"] == pytest.approx(snaps[1]["dy_snap"], abs=tol)
    for e in ("left", "right"):
        assert land[f"fy_{e}"] > 0
        assert land[f"fx_{e}"] == pytest.approx(-mu * land[f"fy_{e}"], abs=10 * tol)


def test_during_a_jump_a_slipping_end_that_would_move_backwards_sticks():
    """92.5 deg, mu = 0.75, e/R = -0.056, free indenter (off-centre sweep, seed 4).
    The far end's unstable slip starts a jump; on it the near end reaches its
    limit, and along the new path the far end would move backwards. It sticks
    (its slip_to_stick event could not fire: its rate is negative from the
    start), and the jump lands with the near end slipping. Before, both ends
    kept slipping, which under a free indenter has no path (-2). Every jump row
    obeys friction, read from the rows alone."""
    tol, mu = 1e-6, 0.7534822701685931
    r = honest(run({"arch": {"phi_deg": 92.51658685994136},
                    "ends": {"support": "friction", "mu": mu},
                    "load": {"path": [0.0, 0.391], "offset": -0.055745310577824024,
                             "indenter": "free"}, "solver": {"tol": tol}}), tol)
    assert r.status == 0, r.message
    back = [e for e in r.events if e.get("reason") == "would reverse"]
    assert [(e["end"], e["during"]) for e in back] == [("left", "snap")]
    (snap,) = [e for e in r.events if e["kind"] == "snap"]
    assert snap["ends_slipping"] == ["right"] and snap["path_obeys_friction"]
    assert snap["force_drop"] > 0
    assert jump_rows_obey_friction(r, mu, tol) == []
    land = [row for row in r.points.rows if row.get("landing")][0]
    assert abs(land["fx_left"]) < mu * land["fy_left"]
    assert land["fx_right"] == pytest.approx(-mu * land["fy_right"], abs=10 * tol)


def test_a_jump_stuck_between_stick_and_slip_names_the_end():
    """110 deg, mu = 0.68, a free indenter on its sidesway branch (random sweep,
    seed 2). During the jump that follows the right end's unroll, the left end
    sits at its friction limit: slipping, it would move backwards; stuck, it
    would leave its cone. The run stops (-2) and says so, naming the end, whose
    forces are on the cone's edge."""
    mu = 0.6821524512628068
    r = run({"arch": {"phi_deg": 110.02904396380487}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": [0.0, 0.5709, 0.0729], "indenter": "free"}})
    assert r.status == -2
    assert "the left end would move backwards if it slipped and leave its cone" in r.message
    last = r.events[-1]
    assert last["end"] == "left" and last["during"] == "snap"
    assert abs(last["fx"]) == pytest.approx(mu * last["fy"], rel=1e-6)


def test_snap_into_both_ends_slipping_under_a_free_indenter_says_why():
    """A snap on which the second end starts to slip, with a free indenter (off-
    centre sweep, seed 4): the jump's mode pair has no path (it only slides the
    arch sideways at fixed dy), sticking the first end gives no path that obeys
    friction, so the run's message says why rather than only that the search ran
    out. (The
    scene this test used before, 119.1 deg, e/R = -0.269, now lands: there the
    first end sticks, as in the test above.)"""
    r = run({"arch": {"phi_deg": 89.86114346261363},
             "ends": {"support": "friction", "mu": 0.7490647021826446},
             "load": {"path": [0.0, 0.51], "indenter": "free", "offset": 0.07566714770486228},
             "solver": {"tol": 1e-6}})
    assert r.status == -2 and "holds nothing horizontally" in r.message
    slips = [e["end"] for e in r.events if e["kind"] == "stick_to_slip"]
    assert sorted(slips) == ["left", "right"]
    assert r.events[-1].get("during") == "snap"


def landing_releases_energy(r, snap):
    """At fixed dy the indenter does no work and friction only takes: the landing
    holds less elastic energy than the state it left. Returns the landing's row."""
    (j,) = [j for j, row in enumerate(r.points.rows) if row.get("landing")]
    k = max(i for i, row in enumerate(r.points.rows[:j]) if row["dy"] == snap["dy_snap"])
    (before, u), (landed, w) = r._states[k], r._states[j]
    assert landed.observe(w)["dy"] == pytest.approx(snap["dy_snap"], abs=1e-9)
    assert landed.energy(w, 4001) < before.energy(u, 4001)
    return r.points.rows[j]


def chain_ends_alike(scene, exact_row, nodes=33):
    """The paper's method (the chain) pushed along the scene's path ends within its
    discretisation error (~2 %, test_chain) of the exact P and dx. Returns its run."""
    chain = run(dict(scene, solver={"model": "chain"}, chain={"nodes": nodes}))
    last = chain.points.rows[-1]
    assert last["dy"] == pytest.approx(exact_row["dy"], abs=1e-9)
    assert last["P"] == pytest.approx(exact_row["P"], rel=0.03)
    assert last["dx"] == pytest.approx(exact_row["dx"], rel=0.03)
    return chain


def rows_breaking_friction(rows, mu, tol, f, k=None):
    """Rows of one path that break the friction law, read from the rows alone to
    the driver's allowances (10 tol in dx, 100 tol in the force scale f): a
    slipping end moving against the way it slips, a stuck end outside its cone."""
    bad = []
    for a, b in zip(rows, rows[1:]):
        for e in ("left", "right"):
            mode = b[f"state_{e}"]
            sgn = {"slip_out": 1, "slip_in": -1}.get(mode, 0)
            if sgn and a[f"state_{e}"] == mode and sgn * (b[f"dx_{e}"] - a[f"dx_{e}"]) < -10 * tol:
                bad.append((k, e, "moves against its slip", b["dy"]))
            if mode == "stuck" and abs(b[f"fx_{e}"]) > mu * b[f"fy_{e}"] + 100 * tol * f:
                bad.append((k, e, "outside its cone", b["dy"]))
    return bad


def jump_rows_obey_friction(r, mu, tol):
    """Every jump path of r, row by row (``rows_breaking_friction``), in the
    model's force scale."""
    f = r._states[0][0].f
    return [b for k, branch in enumerate(r.unstable)
            for b in rows_breaking_friction(branch.rows, mu, tol, f, k)]


@settings(max_examples=8, deadline=None)
@given(phi_deg=st.floats(100, 118), dmu=st.floats(0.005, 0.06), offset=st.floats(0.03, 0.2))
# the searches of these two jumps once crossed to another part of their slip
# branches, and found no landing (test_a_snap_search_does_not_cross_...)
@example(phi_deg=112.0, dmu=0.025390625, offset=0.14453125)
@example(phi_deg=105.71277948906408, dmu=0.009908048992976183, offset=0.05935383218845783)
@example(phi_deg=117.0, dmu=0.011106596555147886, offset=0.091796875)   # no route on
def test_each_snap_says_truly_whether_its_path_obeys_friction(phi_deg, dmu, offset):
    """Off-centre arches in the pinning phase (mu just above the linear theory's
    unfolding boundary, so they snap before dy = 0.55), held indenter: every
    snap's path_obeys_friction agrees with its jump rows read alone, and every
    landing is an admissible static state (stuck ends inside their cones).

    A first jump may also have no landing (-2): an end at its friction limit on
    the way can neither slip (it would move backwards) nor stick (it would leave
    its cone). That is checked from the jump's last row: that end is on its
    cone's edge there."""
    tol = 1e-6
    mu = float(linear.mu_unfold_pin(math.radians(phi_deg))) + dmu
    r = honest(run({"arch": {"phi_deg": phi_deg}, "ends": {"support": "friction", "mu": mu},
                    "load": {"path": [0, 0.55], "offset": offset, "indenter": "held"},
                    "solver": {"tol": tol}}), tol)
    snaps = [e for e in r.events if e["kind"] == "snap"]
    # the pinned phase, pushed past its snap, or a jump with no route on
    no_route = r.status == -2 and "statics gives the jump no route on" in r.message
    assert snaps or no_route, r.message
    if no_route and not snaps:
        end = "left" if "the left end would" in r.message else "right"
        last = r.unstable[-1].rows[-1]
        assert abs(last[f"fx_{end}"]) == pytest.approx(mu * last[f"fy_{end}"],
                                                       abs=100 * tol * last["P"])
    if r.status == 0:
        assert len(snaps) == len(r.unstable)
    for k, snap in enumerate(snaps):
        bad = [b for b in jump_rows_obey_friction(r, mu, tol) if b[0] == k]
        assert snap["path_obeys_friction"] == (not bad)
    for land in (row for row in r.points.rows if row.get("landing")):
        for e in ("left", "right"):
            assert abs(land[f"fx_{e}"]) <= mu * land[f"fy_{e}"] + 100 * tol * land["P"]


def test_an_unstable_slip_whose_branches_lead_nowhere_slides_at_fixed_dy():
    """104 deg, mu = 0.43206, centred: just inside the pinning phase the ends
    slip out from the start, stop at dy = 0.0296 (their dx peaks), and stay stuck
    until dy = 0.0668, where they reach their cones' edges and the slip that
    starts is unstable. The searches along the slip branch (back in dy) meet a
    stick/slip cycle at dy = 0.0465, where an end could neither slip on nor
    stick: no branch leads to a landing. The ends then slide at the jump's own
    dy (``_slide_instead``): the arch held by its ends at each dx, until friction
    holds them again. Checked independently of the slide's equations:

    * its rows: dy fixed, dx growing, and the end's push beyond its cone
      (|fx| > mu fy, why it slides) until the landing, on the cone's edge;
    * energy: at fixed dy the indenter does no work, so the landing holds less
      elastic energy than the state it left;
    * the paper's method: the chain (N = 33), pushed on to dy = 0.12, slides out
      too and ends within its discretisation error (~2 %) of the exact P and dx.

    (Session 17 found a slide at dy = 0.0465 here: the path had jumped across
    the neck between two components of the slip branch, which the engine's
    bordered-determinant guard now stops; test_continuation has the neck.)"""
    phi, mu, tol = 104.00733594731847, 0.4320622745486017, 1e-8
    scene = {"arch": {"phi_deg": phi}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": [0.0, 0.12]}}
    r = honest(run(dict(scene, solver={"tol": tol})), tol)
    assert r.status == 0, r.message
    (snap,) = [e for e in r.events if e["kind"] == "snap"]
    assert snap["route"].startswith("slide at fixed dy") and snap["path_obeys_friction"]
    assert snap["P_before"] > 9.0 and snap["P_after"] < 5.0       # a snap, not a creep
    rows = [row for row in r.unstable[0].rows if row.get("slide")]
    assert len(rows) >= 3
    for row in rows:
        assert row["dy"] == pytest.approx(snap["dy_snap"], abs=1e-9)
    assert all(b["dx"] > a["dx"] for a, b in zip(rows, rows[1:]))
    for row in rows[1:-1]:
        assert abs(row["fx"]) > mu * row["fy"]
    land = landing_releases_energy(r, snap)
    assert abs(land["fx"]) == pytest.approx(mu * land["fy"], abs=100 * tol)
    assert land["dx"] == pytest.approx(rows[-1]["dx"], abs=1e-9)
    chain_ends_alike(scene, r.points.rows[-1])


def test_a_search_that_stops_on_a_path_against_friction_says_so():
    """149.4 deg, mu = 0.0443, centred, held: past its sidesway the left end slips
    in, and at dy = 0.0373 the right end reaches its outward limit. Its jump's
    search ends at a self-contact (status 2) with no landing. On the way the
    right end, slipping out, moves inward: the path breaks the friction law, as
    the rows read alone show. A landing's snap says that (path_obeys_friction);
    this stop now says it too, in its message and on its last event."""
    mu, tol = 0.04427375428003888, 1e-8
    r = honest(run({"arch": {"phi_deg": 149.35637803809604},
                    "ends": {"support": "friction", "mu": mu},
                    "load": {"path": [0.0, 0.2388967252175256]}, "solver": {"tol": tol}}), tol)
    assert r.status == 2 and "before any landing" in r.message
    bad = jump_rows_obey_friction(r, mu, tol)
    assert bad and bad[0][:3] == (0, "right", "moves against its slip")
    assert "the right end moves against the way it slips" in r.message
    assert r.events[-1]["kind"] == "self_contact" and r.events[-1]["during"] == "snap"
    assert r.events[-1]["path_obeys_friction"] is False


def test_a_snap_search_does_not_cross_to_another_part_of_its_slip_branch():
    """116 deg, mu = 0.2832, centred, pushed to half its height and back: just
    inside the pinning phase, the ends slip out, stick at dy = 0.0075, and slip
    again at dy = 0.268, unstably. The slip branch (f_x = -mu f_y) is one curve
    through both stick points, and its part beyond the second passes close to
    the part between them. A long step of the jump's search once crossed over
    (dx fell over a step at whose two ends it rose) and followed that part down
    to the unloaded arch, where it stopped (-2, "reaches fy = 0 at both ends").
    The engine now shortens such a step (Event.of), and the search follows the
    branch through its fold in dy to a landing. Checked independently:

    * the jump's rows, read alone: each slipping end's dx only grows;
    * energy: at fixed dy the indenter does no work and friction only takes,
      so the landing holds less elastic energy than the state it left;
    * the paper's method: the chain (N = 33), pushed to dy = 0.3, snaps too and
      ends within its discretisation error (~2 %, test_chain) of the exact P and
      dx there;
    * the release comes back to the stress-free arch."""
    phi, mu, tol = 116.0, 0.283203125, 1e-8
    h = (1 - math.cos(math.radians(phi))) / math.radians(phi)
    r = honest(run({"arch": {"phi_deg": phi}, "ends": {"support": "friction", "mu": mu},
                    "load": {"path": [0.0, 0.5 * h, 0.0]}}), tol)
    assert r.status == 0, r.message
    (snap,) = [e for e in r.events if e["kind"] == "snap"]
    assert snap["dy_snap"] == pytest.approx(0.268, abs=1e-3)
    assert snap["path_obeys_friction"] and jump_rows_obey_friction(r, mu, tol) == []
    search = r.unstable[0].rows
    assert min(row["dy"] for row in search) < 0.06     # through the fold, not across
    landing_releases_energy(r, snap)
    assert r.points.rows[-1]["dy"] == pytest.approx(0.0, abs=1e-12)
    assert r.points.rows[-1]["P"] == pytest.approx(0.0, abs=100 * tol)

    pushed = {"arch": {"phi_deg": phi}, "ends": {"support": "friction", "mu": mu},
              "load": {"path": [0.0, 0.3]}}
    exact = run(dict(pushed, solver={"tol": tol})).points.rows[-1]
    chain = chain_ends_alike(pushed, exact)
    assert any(e["kind"] == "snap" for e in chain.events)


@settings(max_examples=8, deadline=None)
@given(phi_deg=st.floats(60, 150), mu=st.floats(0.1, 0.8), offset=st.floats(-0.15, 0.15),
       depth=st.floats(0.2, 0.7))
def test_a_released_friction_arch_rests_stress_free_with_its_ends_home(phi_deg, mu, offset,
                                                                       depth):
    """Push a friction arch (held indenter, any offset) and release it to dy = 0.
    At P = 0 the unilateral ends carry no fy, so friction allows no fx: the rest
    state is the stress-free arch, and the held load point forbids a rigid
    shift, so both ends are home. (A run may end earlier with its reason: a
    lift-off, a contact, or a snap without landing; it never stalls.)"""
    tol = 1e-8
    h = (math.cos(offset) - math.cos(math.radians(phi_deg))) / math.radians(phi_deg)
    r = honest(run({"arch": {"phi_deg": phi_deg}, "ends": {"support": "friction", "mu": mu},
                    "load": {"path": [0.0, depth * h, 0.0], "offset": offset,
                             "indenter": "held"}, "solver": {"tol": tol}}), tol)
    assert r.status in (0, 1, 2, -2), r.message
    if r.status == 0:
        rest = r.points.rows[-1]
        assert abs(rest["dy"]) < 1e-9 and abs(rest["P"]) < 1e-6
        for e in ("left", "right"):
            assert abs(rest[f"dx_{e}"]) < 1e-6 and abs(rest[f"fx_{e}"]) < 1e-6


def test_two_ends_on_their_cones_edges_choose_their_modes_together():
    """Held indenter, 100.8 deg, mu = 0.631, e/R = 0.325 (the off-centre sweep, seed
    3). The far (left) end slips first and snaps alone. Later the near end reaches
    its friction limit while the far one slips, on its cone's edge: both ends are
    at their limits at once, and their modes are chosen together (the rate
    problem): the far end sticks and the near one slips, which is unstable, and a
    second snap lands with both ends slipping. Checked independently of the rule:
    every jump row obeys friction, and at the last waypoint both ends are on
    their cones' edges. (The scene this test had, 132 deg at e/R = -0.021, now
    snaps once with both ends slipping, P 42.5 -> 6.7: its search follows the
    unroll of both rolling ends on the way, where it used to go on past them and
    found two snaps. The paper's chain at N = 51 snaps once too, both ends
    slipping, P 41.7 -> 6.6.)"""
    tol, mu = 1e-8, 0.6309794903809673
    r = honest(run({"arch": {"phi_deg": 100.80811226712706},
                    "ends": {"support": "friction", "mu": mu},
                    "load": {"path": [0.0, 0.5695614461745269], "offset": 0.3252700271322105,
                             "indenter": "held"}, "solver": {"tol": tol}}), tol)
    assert r.status == 0, r.message
    snaps = [e for e in r.events if e["kind"] == "snap"]
    assert [s["ends_slipping"] for s in snaps] == [["left"], ["left", "right"]]
    assert all(s["force_drop"] > 0 and s["path_obeys_friction"] for s in snaps)
    assert jump_rows_obey_friction(r, mu, tol) == []
    joint = [e for e in r.events if e.get("reason") == "joint friction rule"]
    assert [(e["kind"], e["end"]) for e in joint] == [("slip_to_stick", "left")]
    (near,) = [e for e in r.events if e["kind"] == "stick_to_slip" and e["end"] == "right"
               and not e.get("during")]
    assert joint[0]["dy"] == near["dy"] == snaps[1]["dy_snap"]
    last = r.points.rows[-1]
    assert last["state_left"] == last["state_right"] == "slip_out"
    for end in ("left", "right"):
        assert abs(last[f"fx_{end}"]) == pytest.approx(mu * last[f"fy_{end}"], abs=10 * tol)


@pytest.mark.parametrize("shooting", ["single", "multiple"])
def test_full_arch_at_large_forces_meets_tol_on_the_re_check(shooting, monkeypatch):
    """170 deg, pinned, off-centre (e/R = 0.294), free indenter, pushed until P ~ 130
    with the near end lying: the far end's long segment amplifies the integrator's
    error some 1e4-fold, and at the default rtol (tol/100) its points read 1.1e-8 on
    the independent re-check. On single shooting (the switch to pieces disabled)
    with integrated shots (the closed form does every shot there since it holds
    by the separatrix, where the lying end's rod is), shot again tighter where
    they amplify it, every point holds to tol. On the default multiple shooting
    past P ~ 60, the pieces amplify less and the closed form does every shot;
    the points hold to tol too."""
    from elastica_bvp.elastica import full_arch
    if shooting == "single":
        monkeypatch.setattr(full_arch, "PIECE_AMPLIFICATION", math.inf)
    r = honest(run({"arch": {"phi_deg": 170.17}, "ends": {"support": "pinned"},
                    "load": {"path": [0.0, 0.59], "indenter": "free", "offset": 0.294},
                    "solver": {"shots": "integrate" if shooting == "single" else "closed"}}),
               1e-8)
    assert r.status == 0 and r.points.rows[-1]["P"] > 100
    if shooting == "single":
        assert r.solver["shot_counts"]["integrate"] > 0
    else:
        assert r._states[-1][0].pieces > 1
    assert "exceed tol" not in r.message
    # The re-check is itself accurate there: at the last points (the flow amplifies
    # errors ~1e4-fold) it agrees within tol/10 with the same residual re-shot by a
    # second, implicit integrator (Radau, rtol 1e-13, atol 1e-16). At its default
    # rtol (tol/1e4, not tightened where the corrector's shots showed the
    # amplification) it was 1.1e-9 off at the last point.
    for m, u in r._states[-3:]:
        assert abs(m.verified_residual(u) - _residual_by_radau(m, u)) <= 0.1 * 1e-8


def _residual_by_radau(m, u):
    """m's scaled residual at u with every segment shot by scipy's Radau."""
    from scipy.integrate import solve_ivp

    from elastica_bvp.elastica import ode

    def shoot(phi, q, rtol, dense=False, length=1.0, free="theta", theta_end=0.0,
              method="closed"):
        y1 = ode._end_state(phi, [float(q[0])], free, theta_end)[:4]
        sol = solve_ivp(ode.rhs, (length, 0.0), y1, method="Radau", rtol=1e-13, atol=1e-16,
                        args=(float(q[1]), float(q[2])))
        assert sol.status == 0, sol.message
        return ode.Shot(y0=sol.y[:, -1], dy0=np.full((4, 3), np.nan), nfev=sol.nfev,
                        method="verify")

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(ode, "shoot", shoot)
        obs, g = m._evaluate(np.asarray(u, dtype=float), 1e-13, "verify")
    G = np.array([row[0] for row in m._equations(obs, g)])
    return float(np.max(np.abs(G / m.residual_scale)))


@settings(max_examples=10, deadline=None)
@given(phi_deg=st.floats(40, 175), support=st.sampled_from(["friction", "pinned", "clamped"]),
       mu=st.floats(0.05, 0.9), frac=st.floats(0.01, 0.3), top=st.floats(0.1, 0.7),
       indenter=st.sampled_from(["held", "free"]))
@example(phi_deg=80.0, support="friction", mu=0.4, frac=0.0036, top=0.3, indenter="free")
@example(phi_deg=165.0, support="friction", mu=0.125, frac=0.25, top=0.5, indenter="held")
def test_mirror_symmetry(phi_deg, support, mu, frac, top, indenter):
    """The arch loaded at e and at -e is one arch seen from either side: the same
    status, the same events with left and right exchanged, and the same rows (P,
    each end's forces, slide and state; Q reversed). Nothing in the physics tells
    left from right, so any difference is the code's. Both examples are starts
    with both friction ends on their cones' edges, where the one-end-at-a-time
    rule used to take the ends in their order. The first, a free indenter: left
    of centre it stopped at dy = 0 with -4, right of centre it ran. The second,
    a held one: on one side it set an end slipping and took it back, on the
    other not. It now takes first the end whose margin falls fastest.

    Pushed to at most 0.7 of the indented point's height, away from the
    asymptote where P grows steeply and each step costs more (a few
    seconds a pair at most, by a scan of the corners)."""
    tol = 1e-8
    phi = math.radians(phi_deg)
    offset = frac * phi
    h = (math.cos(offset) - math.cos(phi)) / phi
    ends = {"support": support, **({"mu": mu} if support == "friction" else {})}

    def scene(e):
        return {"arch": {"phi_deg": phi_deg}, "ends": ends, "solver": {"tol": tol},
                "load": {"path": [0.0, top * h], "offset": e, "indenter": indenter}}

    a, b = honest(run(scene(offset)), tol), honest(run(scene(-offset)), tol)
    assert a.status == b.status, (a.message, b.message)
    flip = {"left": "right", "right": "left"}

    def events(r, swap):
        return sorted((round(ev.get("dy", 0.0), 6) + 0.0, ev["kind"],
                       str(flip.get(ev.get("end"), ev.get("end")) if swap else ev.get("end")))
                      for ev in r.events)

    assert events(a, False) == events(b, True)
    assert len(a.points) == len(b.points)
    np.testing.assert_allclose(a.points["P"], b.points["P"], rtol=100 * tol, atol=100 * tol)
    np.testing.assert_allclose(a.points["Q"], -b.points["Q"], rtol=100 * tol, atol=100 * tol)
    for end in ("left", "right"):
        for c in ("fx", "fy"):
            np.testing.assert_allclose(a.points[f"{c}_{end}"], b.points[f"{c}_{flip[end]}"],
                                       rtol=100 * tol, atol=100 * tol)
        np.testing.assert_allclose(a.points[f"dx_{end}"], b.points[f"dx_{flip[end]}"],
                                   atol=100 * tol)
        assert list(a.points[f"state_{end}"][1:]) == list(b.points[f"state_{flip[end]}"][1:])


@pytest.mark.parametrize("mu", [0.4320622745486017, 0.4321])
def test_the_path_near_the_pinning_boundary_does_not_depend_on_the_step(mu, monkeypatch):
    """104 deg, centred, pushed to 0.12: near the pinning boundary two components
    of the slip branch (fx = -mu fy) pass within ~1e-3 in dx of each other, and
    the branch's topology changes within 1e-4 in mu. A long step once went
    straight across that neck, onto the other component: the run then reported
    the ends slipping out to dy = 0.0465 (or 0.049), where the arch from the
    origin turns back at 0.030 (0.027) and sticks. The independent reference is
    the same run with a twentieth of the largest step, which does not cross the
    neck: every event (kind, end, dy to 100 tol), the snap's route and its
    landing (P, dx) agree. Read alone, the rows before the ends first stick only
    move them out. (At mu = 0.4321 the snap's search back along the slip branch
    also once crossed from one piece to another, past a peak of dx, where the
    bordered determinant has one sign on both: ``Continuation._left_branch``.)"""
    from elastica_bvp import protocol

    phi, tol = 104.00733594731847, 1e-8
    scene = {"arch": {"phi_deg": phi}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": [0.0, 0.12]}, "solver": {"tol": tol}}
    coarse = honest(run(scene), tol)
    monkeypatch.setattr(protocol, "DS_MAX", protocol.DS_MAX / 20)
    fine = honest(run(scene), tol)
    assert coarse.status == fine.status == 0, (coarse.message, fine.message)

    assert [(e["kind"], e.get("end"), e.get("route")) for e in coarse.events] == \
        [(e["kind"], e.get("end"), e.get("route")) for e in fine.events]
    for a, b in zip(coarse.events, fine.events):
        assert a["dy"] == pytest.approx(b["dy"], abs=100 * tol)
    stick = next(e for e in coarse.events if e["kind"] == "slip_to_stick")
    assert 0.02 < stick["dy"] < 0.035
    out = [row["dx"] for row in coarse.points.rows if row["dy"] <= stick["dy"]]
    assert all(b >= a for a, b in zip(out, out[1:]))
    (snap,) = [e for e in coarse.events if e["kind"] == "snap"]
    (snap_f,) = [e for e in fine.events if e["kind"] == "snap"]
    assert snap["dy_snap"] == pytest.approx(snap_f["dy_snap"], abs=100 * tol)
    for key in ("P_after", "dx_after"):
        assert snap[key] == pytest.approx(snap_f[key], abs=100 * tol * max(1.0, snap_f[key]))


@pytest.mark.parametrize("phi,mu,offset,path_to", [
    (116.0, 0.2832, 0.0, 0.35),                    # centred, a large snap
    (104.00733594731847, 0.4325, 0.0, 0.12),      # centred, near the pinning boundary
    (110.0, 0.4, 0.128, 0.4),                      # off-centre: the far end alone slips
])
def test_an_unstable_slip_lands_alike_by_the_branch_search_and_by_the_slide(
        phi, mu, offset, path_to, monkeypatch):
    """Two routes to an unstable slip's landing: the search along the branches
    (the default; equilibria on the slip branch, followed away from the jump's dy
    and back) and the slide at the jump's fixed dy (no equilibria on the way: the
    arch held by its slipping end at each dx, until friction holds it again).
    They share no states, only the start and the landing's definition, so their
    agreement checks each. With ``SLIDE_FIRST`` the first snap is slid, and
    every snap lands on the same equilibrium, to 100 tol."""
    from elastica_bvp import snap_search

    tol = 1e-8
    scene = {"arch": {"phi_deg": phi}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": [0.0, path_to], "offset": offset}, "solver": {"tol": tol}}
    searched = honest(run(scene), tol)
    monkeypatch.setattr(snap_search, "SLIDE_FIRST", True)
    slid = honest(run(scene), tol)
    assert searched.status == slid.status == 0
    a = [e for e in searched.events if e["kind"] == "snap"]
    b = [e for e in slid.events if e["kind"] == "snap"]
    assert len(a) == len(b) >= 1
    assert not a[0]["route"].startswith("slide") and b[0]["route"].startswith("slide at fixed dy")
    for x, y in zip(a, b):
        assert x["dy_snap"] == pytest.approx(y["dy_snap"], abs=100 * tol)
        for key in ("P_after", "dx_after", "dx_left_after"):
            if key in x:
                assert x[key] == pytest.approx(y[key], abs=100 * tol * max(1.0, abs(y[key])))


def test_a_slip_search_that_cycles_partway_slides_at_the_jump_s_own_dy():
    """123 deg, mu = 0.2018, centred (from the random near-boundary pushes, where
    it stopped with -2): the ends stick early and reach their cones' edges at
    dy = 0.415, P = 32, where the slip is unstable. The search back along the
    slip branch meets a stick/slip cycle at dy = 0.143, far from the jump's dy,
    so no slide applied there and the run stopped. The ends now slide at the
    jump's own dy (``_slide_instead``), and P drops to 5.8 as dx goes to 0.50.
    Checked independently: at fixed dy the landing holds less elastic energy
    than the state it left; and the chain (N = 33, the paper's method), which
    snaps there by its own dynamics, ends the push at dy = 0.6 within its
    discretisation error (~2 %) of the exact P and dx."""
    tol = 1e-8
    scene = {"arch": {"phi_deg": 123.018}, "ends": {"support": "friction", "mu": 0.20179},
             "load": {"path": [0.0, 0.6]}}
    r = honest(run(dict(scene, solver={"tol": tol})), tol)
    assert r.status == 0, r.message
    (snap,) = [e for e in r.events if e["kind"] == "snap"]
    assert snap["route"].startswith("slide at fixed dy")
    assert snap["P_before"] > 30 and snap["P_after"] < 6
    # the ends stuck early on, and stayed stuck up to the jump
    stick = [e for e in r.events if e["kind"] == "slip_to_stick"]
    assert stick[0]["dy"] < 0.01 < 0.4 < snap["dy_snap"]
    landing_releases_energy(r, snap)
    chain_ends_alike(scene, r.points.rows[-1])


def test_a_sway_that_would_move_a_slipping_end_back_sticks_it_at_the_branch_point():
    """170 deg, mu = 0.2: both ends slip inward, and at dy = 0.0077 the symmetric
    state meets its sidesway mode. Along the mode one end moves outward, which
    friction stops: it sticks there, and the arch leaves the point on the path
    with that end stuck. Stepping along the mode itself first (as the branch
    switch did) moved that end back 4e-4 in a row still labelled slipping.
    Every row of the path obeys friction, read from the rows alone."""
    tol = 1e-8
    r = honest(run(scene(170, {"support": "friction", "mu": 0.2}, [0, 0.03])), tol)
    assert r.status == 0
    bp, stick = [e for e in r.events if e["kind"] in ("branch_point", "slip_to_stick")]
    assert bp["kind"] == "branch_point" and stick["reason"] == "would reverse in the sway"
    assert stick["dy"] == pytest.approx(bp["dy"], abs=10 * tol)
    assert rows_breaking_friction(r.points.rows, 0.2, tol, r._states[0][0].f) == []
    assert r.points.rows[-1]["state_right"] == "stuck"
    assert r.points.rows[-1]["state_left"] == "slip_in"


def test_a_subcritical_sway_with_both_ends_slipping_is_the_limit_of_small_offsets():
    """133.9 deg, mu = 0.0642, centred (from the random near-boundary pushes): the
    ends slip outward, and at dy = 0.0411 the symmetric state meets a sidesway
    mode whose branch turns back (subcritical). Its search had both ends slip,
    one of them moving inward, and stopped (-2). Friction sticks that end at the
    branch point instead, the arch goes on with the other end slipping, and it
    snaps later, where the stuck end reaches its limit (an unstable slip).

    Independent of that rule: an arch indented slightly off centre meets no
    branch point. Its plain friction rules (the rate of dx crossing zero) stick
    one end just before the symmetric arch's branch point, and its path tends to
    the centred one as the offset shrinks (like sqrt(e), from the sidesway mode's
    vanishing stiffness). The offset e/R = -1e-5 and -1e-6 runs (toward the left
    end, the one the centred run sticks) approach the centred run's second
    friction event and its snap's landing (P, dx) at that rate."""
    tol = 1e-8
    mu = 0.0641806600270215
    base = scene(133.9240092333127, {"support": "friction", "mu": mu}, [0, 0.06], tol=tol)
    centred = honest(run(base), tol)
    assert centred.status == 0, centred.message
    assert rows_breaking_friction(centred.points.rows, mu, tol, centred._states[0][0].f) == []
    kinds = [(e["kind"], e.get("end")) for e in centred.events]
    assert kinds[1:4] == [("branch_point", None), ("slip_to_stick", "left"),
                          ("stick_to_slip", "left")]

    def marks(r):
        limit = [e for e in r.events if e["kind"] == "stick_to_slip" and e["dy"] > 0][0]
        snap = [e for e in r.events if e["kind"] == "snap"][0]
        assert limit["end"] == "left" and snap["dy_snap"] == pytest.approx(limit["dy"], abs=1e-9)
        return np.array([limit["dy"], snap["P_after"], snap["dx_left_after"]])

    ref = marks(centred)
    gaps = []
    for e in (-1e-5, -1e-6):
        off = honest(run(dict(base, load={"path": [0, 0.06], "offset": e})), tol)
        assert off.status == 0 and not [x for x in off.events if x["kind"] == "branch_point"]
        gaps.append(np.abs(marks(off) - ref))
    # a limit other than the centred run's would hold the gaps apart (ratio -> 1);
    # sqrt(e) gives 1/sqrt(10) = 0.32 (observed 0.31-0.34)
    assert np.all((0.2 < gaps[1] / gaps[0]) & (gaps[1] / gaps[0] < 0.45)), gaps


def test_a_snap_whose_ends_roll_and_meet_on_the_way_lands_with_them_touching():
    """139.2 deg, mu = 0.036 (from the random near-boundary pushes): the ends stay
    stuck to dy = 0.167, then slip inward unstably. The jump's search rolls them
    onto the substrate and their tails meet on the axis; it used to stop there
    (status 2). It now goes on with the ends touching, as the path does, and
    lands at the jump's dy with the tips pushing on each other (P 16.1 -> 11.1).
    Independent checks: the landing holds less elastic energy at that dy; the
    jump's rows obey friction, read alone; and the chain (N = 33) snaps into
    touching ends too and ends the push at dy = 0.2 near the exact state. Its
    ends meet one contact radius (a segment, 0.0625) early, so it is held to a
    segment in dx and 6 % in P: 4.4 % at N = 33, 1.5 % at N = 65 (checked)."""
    tol, mu = 1e-8, 0.03602
    sc = scene(139.208, {"support": "friction", "mu": mu}, [0, 0.2], tol=tol)
    r = honest(run(sc), tol)
    assert r.status == 0, r.message
    kinds = [(e["kind"], e.get("during")) for e in r.events]
    assert kinds[:4] == [("stick_to_slip", None), ("rolling_contact", "snap"),
                         ("self_contact", "snap"), ("snap", None)]
    (snap,) = [e for e in r.events if e["kind"] == "snap"]
    assert snap["P_before"] > 16 and snap["P_after"] < 11.5 and snap["path_obeys_friction"]
    landed = landing_releases_energy(r, snap)
    assert jump_rows_obey_friction(r, mu, tol) == []
    p, w = r._states[[i for i, row in enumerate(r.points.rows) if row.get("landing")][0]]
    assert isinstance(p, HalfArchEndsTouching) and w[4] > 0          # the tips push
    assert landed["dx"] < -0.25
    chain = run(dict(sc, solver={"model": "chain"}, chain={"nodes": 33}))
    assert [e for e in chain.events if e["kind"] == "snap"]
    assert [e for e in chain.events if e["kind"] == "self_contact"]
    exact, last = r.points.rows[-1], chain.points.rows[-1]
    assert last["dy"] == pytest.approx(exact["dy"], abs=1e-9)
    assert last["P"] == pytest.approx(exact["P"], rel=0.06)
    assert abs(last["dx"] - exact["dx"]) < 2 / 32


def test_released_through_a_sway_point_with_both_ends_slipping_friction_holds_the_sway():
    """The snap into touching ends above (139.2 deg, mu = 0.036), released: the
    tips unroll, the ends slip outward, and at dy = 0.025 the symmetric state
    meets a sidesway mode, which would move one end back. Held stuck, that end
    would leave its cone at once below the point: friction cannot hold it
    there, so no sway path obeys friction, and the ends slip on together
    (the run had stalled there, -1, taking the stuck path). Checked apart from
    the rule: on the full arch with the left end stuck at the point's dx, the
    state 1e-4 lower has that end outside its cone; and the release, every row
    of it obeying friction, ends at the stress-free arch (P = 0, dx = 0)."""
    from elastica_bvp.elastica.full_arch import FullArch
    from elastica_bvp.numerics.continuation import newton

    tol, mu = 1e-8, 0.03602
    r = honest(run(scene(139.208, {"support": "friction", "mu": mu}, [0, 0.2, 0], tol=tol)), tol)
    assert r.status == 0, r.message
    (bp,) = [e for e in r.events if e["kind"] == "branch_point"]
    assert bp["held_by_friction"] and bp["followed"] == "symmetric"
    f = r._states[0][0].f
    assert rows_breaking_friction(r.points.rows, mu, tol, f) == []
    last = r.points.rows[-1]
    assert abs(last["dy"]) < 1e-12 and abs(last["P"]) < 100 * tol and abs(last["dx"]) < 100 * tol
    k = [i for i, row in enumerate(r.points.rows) if row["dy"] == bp["dy"]][-1]
    half, u = r._states[k]
    full, uf = FullArch.from_half(half, u)
    held = full.with_modes({"left": "stuck"}, {"left": full.observe(uf)["dx_left"]})
    e_dy = np.zeros(len(uf))
    e_dy[-1] = 1.0
    w = np.array(uf, dtype=float)
    w[-1] -= 1e-4
    lower = newton(held, w, e_dy, tol)[0]
    o = held.observe(lower)
    assert abs(o["fx_left"]) > mu * o["fy_left"] + 1e-6


def test_points_that_miss_tol_on_the_re_check_are_said(monkeypatch):
    """Never a silent miss: where the independent re-check of a row reads above tol
    (or NaN), the run's message says how many, the largest and where, and the
    rows carry it. No scene of the tests misses tol (the guards above see to
    that), so the re-check is made to read 10 tol at one row and NaN at another;
    the status is the path's own."""
    from elastica_bvp import protocol
    real = protocol.verify_many

    def worse(items):
        res = list(real(items))
        res[3], res[5] = 10 * 1e-8, math.nan
        return res

    monkeypatch.setattr(protocol, "verify_many", worse)
    r = run({"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
             "load": {"path": [0.0, 0.2]}, "solver": {"tol": 1e-8}})
    assert r.status == 0
    n = len(r.points.rows)
    dy5 = r.points.rows[5]["dy"]
    assert r.message.startswith("The loading path was followed to its last waypoint.")
    assert (f" 2 of {n} points exceed tol on the independent re-check (largest nan at "
            f"dy = {dy5:.6g})") in r.message
    assert r.points.rows[3]["residual"] == pytest.approx(1e-7)
    assert math.isnan(r.points.rows[5]["residual"])
    assert math.isnan(r.summary()["max_residual"])


def test_a_nan_on_a_snap_s_unstable_branch_shows_in_the_summary():
    """The unstable branches' largest residual in summary.json is NaN where any of
    their rows' is (the builtin max passed over a NaN that did not come first).
    Fig. 4a's snap (110 deg, mu = 0.4), its unstable branch's second row set NaN."""
    r = run({"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
             "load": {"path": [0.0, 0.4]}, "solver": {"tol": 1e-8}})
    rows = r.unstable[0].rows
    assert len(rows) >= 3 and not math.isnan(rows[0]["residual"])
    rows[1]["residual"] = math.nan
    assert math.isnan(r.summary()["unstable_max_residual"])


@pytest.mark.slow
def test_a_corrector_at_its_round_off_floor_goes_on_at_tol_1e9_as_integrated_shots_do():
    """A 127.6 deg hinged arch pushed far off centre (e/R = -0.66) under a free
    indenter (the deep-hinged tolerance sweep, seed 274): its left arm lies down
    on the substrate and P climbs to 795 at a limit point and a fold, whose snap
    finds no landing (-2). At tol 1e-9 the run stalled (-1) at P = 687: on the
    closed-form shots the residual there is 2e-11, and Newton's steps stayed at
    1e-9, their round-off floor, above the tol/10 they had to reach, and the
    residual stopped falling. Newton now returns that point where it would
    fail (``newton``), and the run goes on as with integrated shots (a
    second way of shooting, whose floor is lower): the same events, each at
    the same dy to 100 tol."""
    scene = {"arch": {"phi_deg": 127.58406019042155}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.5877164588552948, 0.330348467091291],
                      "indenter": "free", "offset": -0.6600553435747469}}
    tol = 1e-9
    runs = [honest(run({**scene, "solver": {"tol": tol, "shots": shots}}), tol)
            for shots in ("closed", "integrate")]
    for r in runs:
        assert r.status == -2, r.message
    closed, integrated = ([e for e in r.events if e["kind"] != "method_switch"] for r in runs)
    assert [(e["kind"], e.get("end")) for e in closed] == \
        [(e["kind"], e.get("end")) for e in integrated]
    assert "fold" in [e["kind"] for e in closed]
    for a, b in zip(closed, integrated):
        assert a["dy"] == pytest.approx(b["dy"], abs=100 * tol)
    assert max(r.points["P"]) > 790


def test_two_contacts_met_at_one_point_are_both_said_at_every_tol():
    """A 149.7 deg arch on frictionless ends under a free indenter, collocated (the
    variant tolerance sweep, seeds 275 and 276 had two of its kind): its ends fold
    inward until their tips meet on the axis, just as their tangents come down to
    the substrate. Collocation stops at either (it follows neither), and which gap
    was located first was round-off's: "the arch touches itself" at tols 1e-6 and
    1e-7, "the tangent at the end comes down to the substrate" at 1e-8 and 1e-9.
    A stop now records and says the run's other contact too where its gap is
    within 100 tol of zero there, so every tol names both.

    Checked against shooting (a second method, which follows both): its roll of
    both tails and its tips' touch are located within 100 tol of collocation's
    stop in dy; and at the stop the tips stand on the axis and the end's tangent
    lies along the substrate, to 100 tol. The arch sways first (dy = 0.0168:
    nothing holds it sideways); it is followed on its symmetric branch
    (``follow = "symmetric"``)."""
    scene = {"arch": {"phi_deg": 149.74460663609548}, "ends": {"support": "frictionless"},
             "load": {"path": [0.0, 0.497011993190234, 0.13662156619058277],
                      "indenter": "free"}}
    for tol in (1e-6, 1e-9):
        r = honest(run({**scene, "solver": {"method": "collocation", "tol": tol,
                                            "follow": "symmetric"}}), tol)
        assert r.status == 2, r.message
        r.events = [e for e in r.events if e["kind"] != "branch_point"]
        assert {e["kind"] for e in r.events} == {"self_contact", "substrate_contact"}
        assert len({e["dy"] for e in r.events}) == 1
        assert "the arch touches itself" in r.message.lower()
        assert "comes down to the substrate" in r.message and "At the same point" in r.message
        p, u = r._states[-1]
        x, z = p.shape(u)
        obs = p.observe(u)
        assert abs(x[0]) <= 100 * tol and abs(z[0]) <= 100 * tol      # the tip, on the axis
        assert abs(math.sin(obs["theta_end_right"])) <= 100 * tol
        shot = run({**scene, "solver": {"method": "shooting", "tol": tol,
                                        "follow": "symmetric"}})
        roll, touch = [e for e in shot.events if e["kind"] != "branch_point"][:2]
        assert (roll["kind"], roll["end"], touch["kind"]) == ("rolling_contact", "both",
                                                               "self_contact")
        for e in (roll, touch):
            assert e["dy"] == pytest.approx(r.events[0]["dy"], abs=100 * tol)


def test_a_stall_where_collocation_cannot_take_over_stops_and_says_why(monkeypatch):
    """A 19.9 deg arch pushed off-centre under force control (a random sweep's
    scene, solver.method = "auto"): its right arm comes down onto the substrate and
    is held there; pushed on, the load point nears the substrate and the force
    climbs at nearly fixed dy until the shooting corrector stalls. Under "auto"
    collocation takes over a stall, but it has no form for a rod held on the
    substrate: that used to escape as a ValueError (a traceback). The run now stops
    (-1) and says both: the stall and why collocation could not take it.

    That scene itself now reaches its waypoint (its stall was a stick on a slide
    rate at round-off: test_rod_on_friction_substrate's
    test_a_slide_that_comes_to_rest_under_a_growing_push_does_not_stick_on_round_off),
    so the stall is made here, on the held rod's path from P = 20 on.

    There the load point has come down onto the substrate, and the stall says how
    high it stands. That height is checked against the stress-free arch's: its
    point at s_e stands (cos(e/R) - cos(phi)) / phi above the substrate, so after
    dy the load point stands that minus dy."""
    real_step = Continuation.step

    def stalls_on_the_held_rod(self):
        if isinstance(self.p, FullArchRodOnSubstrate) and self.point.u[-1] > 20.0:
            raise ContinuationError("the corrector does not converge (made by the test)",
                                    self.p, self.point.u)
        return real_step(self)

    monkeypatch.setattr(Continuation, "step", stalls_on_the_held_rod)
    tol = 1e-8
    phi, offset = 19.90308070572483, 0.13004222197045506
    r = run({"arch": {"phi_deg": phi}, "ends": {"support": "friction", "mu": 0.9338292527848034},
             "load": {"path": [0.0, 23.672964826592192], "offset": offset,
                      "control": "force"}, "solver": {"tol": tol}})
    assert r.status == -1
    said = re.search(r"There the load point stands (\S+) above the substrate "
                     r"\(dy = (\S+), P = (\S+)\)", r.message)
    assert said, r.message
    h, dy, P = map(float, said.groups())
    assert 0 <= h <= 1e-3 and P > 20.0
    p = math.radians(phi)
    # dy is said to 6 digits and the height to 2: they agree to what is said
    assert (math.cos(offset) - math.cos(p)) / p - dy == pytest.approx(
        h, abs=5e-7 * dy + 0.05 * h + 100 * tol)
    assert r.message.startswith(TERMINATION_MESSAGES[-1])
    assert ("solver.method = 'auto' cannot hand it to collocation there: collocation "
            "does not follow a rod held on the substrate") in r.message
    held = [e for e in r.events if e["kind"] == "substrate_contact"]
    assert held and held[0]["ends"] == "rod on substrate" and held[0]["followed"]
    assert r.points["residual"].max() <= tol and not np.isnan(r.points["P"]).any()
    assert "method_switch" not in [e["kind"] for e in r.events]


def test_a_snap_whose_search_rolls_a_spring_tail_lands_at_every_tol():
    """158.1 deg on springs (k = 4.47), held indenter, force control, pushed to
    P = 17.7 and released to 3.29 (the releases tolerance sweep, seed 171). The
    push leaves its branch point at P = 5.4519 with a snap whose search rolls
    the left tail onto the substrate and lands. At tol 1e-6 the rolled tail's
    unroll was located 3.5e-18 past the roll (the engine's secant through a
    disarmed start), the search went back to the branch point, and the run
    stopped with no landing (-2). Independent check: tol 1e-9, where it lands;
    at 1e-6 the same events in the same order, each at its dy to 100 tol."""
    scene = {"arch": {"phi_deg": 158.05477281807012},
             "ends": {"support": "spring", "k": 4.473683169646341},
             "load": {"indenter": "held", "control": "force",
                      "path": [0.0, 17.700361828083942, 3.2877711742561773]}}

    def events(tol):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 0, r.message
        return r.events

    loose, tight = events(1e-6), events(1e-9)
    assert [(e["kind"], e.get("end")) for e in loose] == \
        [(e["kind"], e.get("end")) for e in tight]
    for a, b in zip(loose, tight):
        assert a["dy"] == pytest.approx(b["dy"], abs=100 * 1e-6)


def test_stick_slip_rules_that_cycle_on_the_arclength_protocol_stop_at_the_dead_end():
    """A 102.6 deg friction arch (mu = 0.73, free indenter), arclength protocol
    (the variant draws' seed 235): past the right end's unroll the left end's slip
    velocity reverses at dy = 0.405612, where, stuck, its margin falls too, both
    to second order. The rules used to switch it round points 1e-7 apart until
    MAX_STEPS (2000 rounds, over 5 min). The run now stops there (-5), saying so,
    at both tols. Checked at the stop without the rules: on corrected points
    3e-3 either way along each branch, the end stuck leaves its cone and
    slipping moves backwards; and the quasi-static protocol's snap search meets
    the same cycle (-2) at the same dy."""
    scene = {"arch": {"phi_deg": 102.60313003119276},
             "ends": {"support": "friction", "mu": 0.7294165201403526},
             "load": {"path": [0.0, 0.5377909462387713], "indenter": "free",
                      "protocol": "arclength"}}
    mu = scene["ends"]["mu"]
    stops = {}
    for tol in (1e-6, 1e-9):
        r = honest(run({**scene, "solver": {"tol": tol}}), tol)
        assert r.status == -5, r.message
        assert "The stick/slip rules cycle at" in r.message and "the left end" in r.message
        assert len(r.events) < 20
        stops[tol] = r.events[-1]["dy"]
    assert stops[1e-6] == pytest.approx(stops[1e-9], abs=100 * 1e-6)
    p, u = r._states[-1]
    obs = p.observe(u)
    assert obs["dy"] == pytest.approx(stops[1e-9], abs=1e-12)
    stuck = p.with_modes({"left": "stuck"}, {"left": obs["dx_left"]})
    slipping = p.with_modes({"left": "slip_out"})
    for q, leaves in ((stuck, lambda o: mu * o["fy_left"] - abs(o["fx_left"])),
                      (slipping, lambda o: o["dx_left"] - obs["dx_left"])):
        t = tangent(q, u, np.eye(len(u))[-1] / q.scale)
        for sign in (1, -1):
            v = newton(q, u + sign * 3e-3 * t * q.scale, sign * t, 1e-11)
            assert v is not None
            assert leaves(q.observe(v[0])) < -1e-3 * 3e-3 ** 2
    quasi = run({**scene, "load": {**scene["load"], "protocol": "quasistatic"},
                 "solver": {"tol": 1e-9}})
    assert quasi.status == -2, quasi.message
    said = re.search(r"The stick/slip rules cycle at dy = (\S+) ", quasi.message)
    assert said and float(said.group(1)) == pytest.approx(stops[1e-9], abs=1e-6)
