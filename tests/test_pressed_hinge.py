"""Pressed hinges: a pinned end whose tangent comes down to the substrate is held there,
and the rod beside it then lies on the substrate.

The model (half_arch.py): past that point the rod beside the hinge leans on the
substrate, and in the limit of a point hinge the end is held at theta = pi by a
one-sided reaction moment. Checked against independent sources: the discrete
chain, which knows nothing of this rule (its substrate pushes on the node next
to the hinge, one segment away); the sign the Lagrange multiplier must have; the
reversibility of a frictionless, conservative arch; and the full arch.
"""
import math

import numpy as np
import pytest

from elastica_bvp import load_scene, run
from elastica_bvp.chain.dynamics import ChainRun, Options
from elastica_bvp.handoff import _standing

PHI = 140.0
PINNED = {"arch": {"phi_deg": PHI}, "ends": {"support": "pinned"}}


def _kappa_end(r, end="right"):
    return [m.observe(u)[f"kappa_end_{end}"] for m, u in r._states]


def _relaxed_chains(sc, r, ns=(41, 81, 161)):
    """Chains laid on the run's last exact state and relaxed there (EA = 1e6): for
    each N, the chain's P and its substrate forces N_i; and P0, the fit
    P0 + c1 a + c2 a^2 over a = 2/(N - 1) (the couple at a hinge has an arm of one
    segment, so the chain's error has an O(a) part)."""
    row = r.points.rows[-1]
    model, u = r._states[-1]
    x, y = model.shape(u, 4001)
    out = []
    for n in ns:
        scene = load_scene(dict(sc, solver={"model": "chain"}, chain={"nodes": n, "stretch": 1e6}))
        sim = ChainRun(scene, Options(**scene.chain))
        z = sim.configuration(x, y, row["dy"], 0.0, _standing(row))
        z, balance, relaxed = sim.relax(z, row["dy"])
        assert relaxed
        F, N = sim._forces(z, np.zeros(n, dtype=complex))
        out.append((sim, F[sim.c].imag, N))
    a = np.array([2.0 / (n - 1) for n in ns])
    P0 = np.linalg.solve(np.vstack([np.ones(3), a, a ** 2]).T, [P for _, P, _ in out])[0]
    return out, P0


def test_the_chain_converges_to_the_pressed_hinge():
    """140 deg, pinned, pushed to dy = 0.45, past the point (dy = 0.299) where the
    ends' tangents reach the substrate. The chain relaxed there at N = 41, 81 and
    161 (EA = 1e6) extrapolates to the exact P. The chain's couple has an arm of one
    segment, so its error has an O(a) part besides the O(a^2): the fit is
    P0 + c1 a + c2 a^2, and what is left is the finite stretching (4e-5 at
    EA = 1e6) and the O(a^3) remainder. A hinge that ignored the substrate would
    carry 14 % less."""
    sc = dict(PINNED, load={"path": [0.0, 0.45]})
    r = run(sc)
    assert r.status == 0 and [e["kind"] for e in r.events] == ["end_pressed"]
    row = r.points.rows[-1]
    chains, P0 = _relaxed_chains(sc, r)
    for sim, P, N in chains:
        # the chain's substrate holds the node beside each hinge, and only that one
        assert N[1] > 0 and N[-2] > 0 and np.all(N[2:-2] == 0)
    assert P0 == pytest.approx(row["P"], rel=5e-4)
    assert abs(chains[-1][1] / row["P"] - 1) > 2e-3      # the finest chain alone is further off
    free = run(dict(sc, contact={"substrate": False}))     # the hinge turns on, into the table
    assert free.points.rows[-1]["P"] < 0.9 * row["P"]


def test_the_reaction_moment_has_the_multipliers_sign_and_the_loop_is_reversible():
    """The constraint is theta_end <= pi, so the bending moment at the pressed end,
    kappa_end - phi, must be <= 0 (KKT). A pinned arch has no friction: unloaded, it
    retraces its path, and the hinge is released where it was pressed."""
    r = run(dict(PINNED, load={"path": [0.0, 0.45, 0.4, 0.35, 0.2, 0.0]}))
    assert r.status == 0
    (on,) = [e for e in r.events if e["kind"] == "end_pressed"]
    (off,) = [e for e in r.events if e["kind"] == "end_released"]
    tol = r.scene.tol
    assert off["dy"] == pytest.approx(on["dy"], abs=10 * tol)
    assert off["P"] == pytest.approx(on["P"], rel=10 * tol)
    phi = math.radians(PHI)
    pressed = [k for (m, _), k in zip(r._states, _kappa_end(r)) if m.pressed]
    assert pressed and max(pressed) <= phi + 10 * tol and min(pressed) < phi - 1.0
    # unloading passes through the loading states: compare at the waypoints, where
    # both runs land to tol
    up = run(dict(PINNED, load={"path": [0.0, 0.2, 0.35, 0.4]}))
    half = len(r.points.rows) // 2
    for w in (0.2, 0.35, 0.4):
        (a,) = [row for row in up.points.rows if abs(row["dy"] - w) < 1e-9]
        (b,) = [row for row in r.points.rows[half:] if abs(row["dy"] - w) < 1e-9]
        assert b["P"] == pytest.approx(a["P"], rel=100 * tol)
    assert r.points.rows[-1]["P"] == pytest.approx(0.0, abs=1e-8)


def test_half_and_full_arch_agree_on_pressed_hinges():
    sc = dict(PINNED, load={"path": [0.0, 0.4]})
    half, full = run(sc), run(dict(sc, solver={"model": "full"}))
    assert half.status == full.status == 0
    assert [e["end"] for e in full.events if e["kind"] == "end_pressed"] == ["left", "right"]
    (h,) = [e for e in half.events if e["kind"] == "end_pressed"]
    for e in full.events:
        assert e["dy"] == pytest.approx(h["dy"], abs=10 * half.scene.tol)
    assert full.points.rows[-1]["P"] == pytest.approx(half.points.rows[-1]["P"], rel=1e-6)


def test_a_pressed_or_lying_half_arch_hands_over_to_the_full_arch_unchanged():
    """A symmetric half-arch state with its hinges pressed, or lying, handed to the
    full arch (FullArch.from_half, as at a sidesway point or a spring end's roll;
    no scene of the tests sways from these geometries) is an equilibrium of the
    full arch's own equations (residual <= tol) with the same P, dy and dx at
    both ends. 168 deg pinned (examples/pressed_hinges_168_lying.toml): pressed
    at dy = 0.075, lying from 0.258."""
    from elastica_bvp.elastica.full_arch import FullArch
    tol = 1e-8
    r = run({"arch": {"phi_deg": 168.0}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.3]}, "solver": {"tol": tol}})
    seen = set()
    for half, u in r._states:
        stage = ("lying" if half.lying else "pressed") if half.pressed else None
        if stage is None or stage in seen:
            continue
        seen.add(stage)
        full, v = FullArch.from_half(half, u)
        assert full.pressed_ends == frozenset({"left", "right"})
        assert full.lying_ends == (frozenset({"left", "right"}) if stage == "lying"
                                   else frozenset())
        res, _ = full.residual_jacobian(v)
        assert np.max(np.abs(res / full.residual_scale)) <= tol, stage
        a, b = half.observe(u), full.observe(v)
        for key in ("P", "dy"):
            assert b[key] == pytest.approx(a[key], abs=10 * tol), (stage, key)
        for end in ("left", "right"):
            assert b[f"dx_{end}"] == pytest.approx(a["dx_right"], abs=10 * tol), (stage, end)
    assert seen == {"pressed", "lying"}


def test_off_centre_each_hinge_presses_and_lies_on_its_own_and_the_loop_closes():
    """150 deg, e/R = 0.3, pushed to dy = 0.6 and released: the near (right) end presses
    first, then the left one; each end's curvature falls to 0 in turn, where the rod
    beside its hinge lies down on the substrate. The arch is conservative, so
    unloading undoes every transition in reverse order at the same dy."""
    r = run(dict(PINNED, arch={"phi_deg": 150.0},
                 load={"path": [0.0, 0.6, 0.0], "offset": 0.3}))
    assert r.status == 0
    tol = r.scene.tol
    ev = [(e["kind"], e["end"], e["dy"]) for e in r.events]
    on = [e for e in ev if e[0] in ("end_pressed", "lying_contact")]
    off = [e for e in ev if e[0] in ("end_released", "lying_released")]
    assert [e[:2] for e in on] == [("end_pressed", "right"), ("end_pressed", "left"),
                                  ("lying_contact", "right"), ("lying_contact", "left")]
    assert [e[1] for e in off] == [e[1] for e in on][::-1]
    for a, b in zip(on, off[::-1]):
        assert b[2] == pytest.approx(a[2], abs=10 * tol)
    # the last pressed state before the rod lies down: its curvature has come to 0
    for end in ("right", "left"):
        lying = [end in m.lying_ends for m, _ in r._states]
        i = lying.index(True) - 1
        assert r._states[i][0].pressed_ends >= {end} and not lying[i]
        assert _kappa_end(r, end)[i] == pytest.approx(0.0, abs=100 * tol)
    assert max(row["residual"] for row in r.points.rows) <= tol


@pytest.mark.parametrize("phi_deg, dys, stage", [
    (140.0, (0.20, 0.21, 0.22), "hinge"),
    (140.0, (0.40, 0.41, 0.42), "pressed"),
    (175.0, (0.25, 0.26, 0.27), "lying")])
def test_virtual_work_the_force_is_the_energys_slope_in_every_stage(phi_deg, dys, stage):
    """A pinned arch is conservative: E(dy2) - E(dy0) = int P ddy. The integral by
    Simpson's rule over three waypoints h = 0.01 apart (error ~ h^5 P^(4)/90) and the
    bending energy, flat rod included, by Simpson on 4001 samples: they agree to
    1e-6. A wrong reaction (the hinge's couple, the lying contact's force) or a
    wrong flat length would show at first order."""
    r = run(dict(PINNED, arch={"phi_deg": phi_deg}, load={"path": [0.0, *dys]}))
    E, P = [], []
    for w in dys:
        (i,) = [k for k, row in enumerate(r.points.rows) if abs(row["dy"] - w) < 1e-9]
        m, u = r._states[i]
        E.append(m.energy(u, 4001))
        P.append(r.points.rows[i]["P"])
    assert {"hinge": not m.pressed, "pressed": m.pressed and not m.lying,
            "lying": m.lying}[stage]
    h = dys[1] - dys[0]
    assert E[2] - E[0] == pytest.approx(h / 3 * (P[0] + 4 * P[1] + P[2]), rel=1e-6)


def test_the_chain_converges_to_the_lying_rod():
    """168 deg at dy = 0.30, 0.034 of rod lying flat beside each hinge: relaxed chains
    (N = 41, 81, 161, EA = 1e6) extrapolate to the exact P as for the pressed hinge;
    the lying contact's place is O(a) on the chain too, so 1e-3. The chain's
    substrate holds the nodes the exact flat part covers, give or take one."""
    sc = dict(PINNED, arch={"phi_deg": 168.0}, load={"path": [0.0, 0.30]})
    r = run(sc)
    assert [e["kind"] for e in r.events] == ["end_pressed", "lying_contact"]
    row = r.points.rows[-1]
    flat = 1.0 - row["s_contact"]
    chains, P0 = _relaxed_chains(sc, r)
    for sim, P, N in chains:
        held = int(np.count_nonzero(N[1:sim.chain.n // 2]))     # beside the left hinge
        assert abs(held - flat / sim.chain.a) <= 1.5
    assert P0 == pytest.approx(row["P"], rel=1e-3)


def test_the_run_reports_pressed_hinges_only_where_they_can_occur():
    inc = run(dict(PINNED, load={"path": [0.0, 0.01]})).effects["included"]
    assert any(e.startswith("pressed hinges") for e in inc)
    fr = run({"arch": {"phi_deg": PHI}, "ends": {"support": "friction", "mu": 0.4},
              "load": {"path": [0.0, 0.01]}}).effects["included"]
    assert not any(e.startswith("pressed hinges") for e in fr)
    off = run(dict(PINNED, load={"path": [0.0, 0.01]}, contact={"substrate": False}))
    assert not any(e.startswith("pressed hinges") for e in off.effects["included"])


# deep hinged arches under a free indenter, on their sidesway branch, whose pressed
# hinge's moment returns to zero while the hinge, released, would turn below the
# substrate at once (the sweeps' former -5: random_scenes --focus pinned --seed 5,
# and --seed 1): the loading cannot pass, and the arch snaps
FOLDS = {
    "177.7": {"arch": {"phi_deg": 177.7364612169155}, "ends": {"support": "pinned"},
              "load": {"path": [0.0, 0.3058], "indenter": "free"}, "solver": {"tol": 1e-6}},
    "167.5": {"arch": {"phi_deg": 167.48316861825106}, "ends": {"support": "pinned"},
              "load": {"path": [0.0, 0.3373], "indenter": "free"}, "solver": {"tol": 1e-6}},
}


def _fold_and_snap(r):
    kinds = [e["kind"] for e in r.events]
    i = kinds.index("fold")
    fold = r.events[i]
    snap = next(e for e in r.events[i:] if e["kind"] == "snap")
    return fold, snap


@pytest.mark.parametrize("name", FOLDS)
def test_a_pressed_hinge_s_release_that_the_loading_cannot_pass_is_a_fold(name):
    """At the point both of the hinge's geometries meet (theta_end = pi, no moment).
    From the two models' own tangents, independently of the driver's rule: pressed,
    kappa_end grows past phi with dy (the moment would pull); released, theta_end
    grows past pi (the hinge would turn below the substrate). So neither goes on
    with the push, both go back with it: the two branches join as the halves of a
    fold do, and the arch snaps. The jump, at fixed dy, releases elastic energy
    (P does no work), and it lands on an admissible state: the hinge above the
    substrate, every point within tol."""
    from elastica_bvp.numerics.continuation import tangent
    r = run(FOLDS[name])
    assert r.status == 0, r.message
    fold, snap = _fold_and_snap(r)
    end, k = fold["end"], 0 if fold["end"] == "right" else 3
    assert fold["at"] == "pressed hinge's release" and snap["cause"] == "fold"
    assert snap["dy_snap"] == fold["dy"] and snap["force_drop"] > 0.3 * fold["P"]
    # the first round of the release and the press at the fold is taken back
    assert not [e for e in r.events if e["kind"] in ("end_released", "end_pressed")
                and e.get("end") == end and abs(e["dy"] - fold["dy"]) < 1e-9]
    at = [(m, u) for (m, u), row in zip(r._states, r.points.rows)
          if abs(row["dy"] - fold["dy"]) < 1e-12 and end in m.pressed_ends]
    pressed, u = at[-1]
    phi = pressed.phi
    assert u[k] == pytest.approx(phi, abs=1e-5)            # no moment
    hinged, v = pressed.switch_pressed(u, end)
    slopes = {}
    for name_, (m, w) in {"pressed": (pressed, u), "hinged": (hinged, v)}.items():
        e = np.zeros(len(w))
        e[-1] = 1.0
        t = tangent(m, w, e / m.scale) * m.scale
        slopes[name_] = t[k] / t[-1]
    assert slopes["pressed"] > 0 and slopes["hinged"] > 0, slopes
    # the jump releases energy, and lands admissibly
    (j,) = [j for j, row in enumerate(r.points.rows) if row.get("landing")]
    landed, w = r._states[j]
    assert r.points.rows[j]["dy"] == pytest.approx(fold["dy"], abs=1e-9)
    assert landed.energy(w, 4001) < pressed.energy(u, 4001)
    obs = landed.observe(w)
    assert end not in landed.pressed_ends and obs[f"theta_end_{end}"] < np.pi
    assert all(g > 0 for g in landed.contact_gaps(w).values())
    assert max(r.points["residual"]) <= r.scene.tol


def test_the_snap_from_a_hinge_s_release_lands_where_the_chain_does(monkeypatch):
    """The chain, which knows nothing of pressed hinges (its substrate pushes on the
    node next to the hinge), goes the same way: handed the state before the fold
    (the driver's old -5 there), it snaps later (its hinge holds longer, an O(a)
    error) and comes to rest on the exact landing's branch: at the end of the path
    P within 3 % and the indented point within a node spacing."""
    import elastica_bvp.contact_rules as contact_rules
    exact = run(FOLDS["177.7"])
    monkeypatch.setattr(contact_rules.ContactRules, "_contact_fold", lambda *a: None)
    chained = run(dict(FOLDS["177.7"], solver={"tol": 1e-6, "dead_end": "chain"}))
    assert chained.solver["exact_status"] == -5 and chained.status == 0
    assert any(e["kind"] == "snap" and e.get("model") == "chain" for e in chained.events)
    a = 2.0 / (chained.scene.chain["nodes"] - 1)
    end_e, end_c = exact.points.rows[-1], chained.points.rows[-1]
    assert end_c["model"] == "chain" and end_c["dy"] == pytest.approx(end_e["dy"])
    assert end_c["P"] == pytest.approx(end_e["P"], rel=0.03)
    assert abs(end_c["x_p"] - end_e["x_p"]) <= a


def test_a_snap_s_search_follows_the_contact_transitions_on_its_way():
    """167.5 deg: from the fold at the hinge's release, the search along the unstable
    branch passes two changes of the other end's contact, the rod beside it lifting
    off the substrate and lying down again. It goes on in each new geometry (before,
    a release went unseen and a new contact stopped the search), and every state it
    passes keeps to its geometry: the landing it finds is admissible (above), and
    the loading path completes."""
    r = run(FOLDS["167.5"])
    assert r.status == 0, r.message
    fold, snap = _fold_and_snap(r)
    i, j = r.events.index(fold), r.events.index(snap)
    on_way = [(e["kind"], e["end"]) for e in r.events[i + 1:j]]
    assert on_way == [("lying_released", "right"), ("lying_contact", "right")]
    assert all(e["during"] == "snap" for e in r.events[i + 1:j])
    # each transition lies between the fold's dy and below it: the unstable branch
    # turns back in dy, then comes forward again to land at the fold's dy
    assert all(e["dy"] < fold["dy"] for e in r.events[i + 1:j])


def _arclength_to_its_waypoint(phi_deg, top, tol):
    """A deep hinged arch under a free indenter, pushed to dy = top under the
    arclength protocol (random sweep scenes): (scene, run), the run checked to end
    at its waypoint, every row within tol, no event state passed twice (a curve
    retraced would pass them again)."""
    scene = {"arch": {"phi_deg": phi_deg}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, top], "indenter": "free", "protocol": "arclength"},
             "solver": {"tol": tol}}
    r = run(scene)
    assert r.status == 0, r.message
    assert r.points["residual"].max() <= tol
    seen = [(e["kind"], e.get("end"), round(e["dy"], 6), round(e["P"], 4)) for e in r.events]
    assert len(set(seen)) == len(seen), "a state passed twice: the curve was retraced"
    return scene, r


def test_the_arclength_protocol_follows_a_lying_rods_release_on_past_the_fold():
    """A 161.7 deg hinged arch under a free indenter (a random sweep's scene, run
    with load.protocol = "arclength"): it sways, its right hinge is pressed and the
    rod beside it lies down; past the fold in dy the curve comes back down until
    the lying rod peels back to the hinge (lying_released). The curve goes on there
    in the pressed geometry, still against the loading. It used to be turned back
    by the loading's direction into the lying geometry and retrace the curve, round
    and round between the two releases, until the step limit (-3, after 20,000
    steps). Checked: the path is the quasi-static one up to its fold; no state is
    passed twice; the curve goes on down past the release; the run ends at its
    waypoint, every row within tol."""
    tol = 1e-6
    scene, r = _arclength_to_its_waypoint(161.68644732038697, 0.6034230442416381, tol)
    fold = next(e for e in r.events if e["kind"] == "fold")
    release = next(e for e in r.events if e["kind"] == "lying_released")
    assert release["dy"] < fold["dy"]
    k = next(i for i, row in enumerate(r.points.rows)
             if abs(row["dy"] - release["dy"]) <= 10 * tol and row["P"] == pytest.approx(
                 release["P"], abs=1e-6 * release["P"]) and i > 0)
    assert r.points["dy"][k + 1] < r.points["dy"][k]     # on down, against the loading
    # up to its fold the curve is the quasi-static path's: the same events, at the
    # same dy and P (a fold ends the quasi-static path: it snaps there)
    q = run({**scene, "load": {**scene["load"], "protocol": "quasistatic"}})
    qfold = next(e for e in q.events if e["kind"] == "fold")
    upto = r.events[:r.events.index(fold) + 1]
    assert [e["kind"] for e in upto] == [e["kind"] for e in q.events[:len(upto)]]
    for a, b in zip(upto, q.events):
        assert a["dy"] == pytest.approx(b["dy"], abs=10 * tol)
        assert a["P"] == pytest.approx(b["P"], abs=10 * tol * max(1.0, a["P"]))
    assert qfold["dy"] == pytest.approx(fold["dy"], abs=10 * tol)


def test_a_run_that_goes_round_a_loop_until_its_steps_run_out_says_so(monkeypatch):
    """The same scene with the old orientation put back (the new geometry's branch
    oriented by the loading, which retraced the curve) and a step limit of 1500:
    the run stops (-3) and its message says it went round a loop, naming one
    round's events. On a path that does not loop, the same limit adds no such
    note."""
    import elastica_bvp.protocol as protocol
    monkeypatch.setattr(protocol, "MAX_STEPS", 1500)
    scene = {"arch": {"phi_deg": 161.68644732038697}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.6034230442416381], "indenter": "free",
                      "protocol": "arclength"}, "solver": {"tol": 1e-6}}
    with monkeypatch.context() as m:
        m.setattr(protocol.Driver, "_entering", lambda self, prob, u, lam_sign: None)
        r = run(scene)
    assert r.status == -3
    assert "The path went round a loop" in r.message
    assert "lying_released (right)" in r.message and "fold" in r.message
    monkeypatch.setattr(protocol, "MAX_STEPS", 40)
    r = run(scene)
    assert r.status == -3 and "loop" not in r.message


def test_the_arclength_protocol_passes_a_hinges_release_fold():
    """A 169.6 deg hinged arch under a free indenter (a random sweep's scene): its
    left hinge, pressed, is let go where the push cannot pass (the released hinge
    would turn below the substrate), a fold of the path whose two halves are the
    pressed and the released branch. The quasi-static protocol snaps there. The
    arclength protocol used to stop (-5, a dead end); it follows the curve through
    the fold, on the released branch with the loading undone, to its waypoint."""
    tol = 1e-8
    scene, r = _arclength_to_its_waypoint(169.56837612669173, 0.4261701062865892, tol)
    fold = next(e for e in r.events if e["kind"] == "fold")
    assert fold["at"] == "pressed hinge's release" and fold["end"] == "left"
    k = max(i for i, row in enumerate(r.points.rows) if abs(row["dy"] - fold["dy"]) <= 10 * tol)
    assert r.points["dy"][k + 1] < r.points["dy"][k] - 1e-4     # the loading undone
    # the same fold, where the quasi-static push snaps from it
    q = run({**scene, "load": {**scene["load"], "protocol": "quasistatic"}})
    qfold = next(e for e in q.events if e["kind"] == "fold")
    assert qfold["at"] == fold["at"]
    assert qfold["dy"] == pytest.approx(fold["dy"], abs=10 * tol)
    assert qfold["P"] == pytest.approx(fold["P"], abs=10 * tol * fold["P"])
    snap = next(e for e in q.events if e["kind"] == "snap")
    assert snap["cause"] == "fold" and snap["dy_snap"] == pytest.approx(fold["dy"], abs=10 * tol)
    # past the fold the curve is the snap's unstable branch: its search meets the
    # same transitions, at the same dy and P
    on_search = [e for e in q.events if e.get("during") == "snap"]
    after = [e for e in r.events[r.events.index(fold) + 1:]
             if e["kind"] not in ("fold", "limit_point")][:len(on_search)]
    assert on_search and [(e["kind"], e["end"]) for e in after] == [
        (e["kind"], e["end"]) for e in on_search]
    for a, b in zip(after, on_search):
        assert a["dy"] == pytest.approx(b["dy"], abs=10 * tol)
        assert a["P"] == pytest.approx(b["P"], abs=10 * tol * b["P"])


def test_the_arclength_protocol_leaves_a_pitchforks_vertex_the_way_the_control_goes():
    """A 165.3 deg hinged arch, off centre (e/R = 0.024), under a free indenter and
    the arclength protocol (seed 466 of the variant draws): past its fold the curve
    comes back down to a branch point at dy = 0.4492 along the branch that folds
    there (met along its mode). The other branch moves the control, and its two
    halves are no mirror images. The run used to pick one by the mirror key, a
    round-off component of the load point (5e-5 against the control's 0.1): one
    half is a closed loop back to the point, gone round three times at tol 1e-6.
    It now takes the half the control goes on along, toward its waypoint.
    Checked at three tols: one branch point, no fold or limit point reported
    at it (at tol 1e-7 they were located first: they are its own), no state
    passed twice, the rows past it rising to the waypoint; the same events at
    every tol, to 100 tol. An independent route to that branch: the quasi-static
    protocol snaps from the fold at dy = 0.4536 and lands on it. Its P at the
    waypoint is the arclength run's, to 10 tol."""
    scene = {"arch": {"phi_deg": 165.27955802806062}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.4689679218833558], "offset": 0.023848451768331776,
                      "indenter": "free", "protocol": "arclength"}}
    q = run({**scene, "load": {**scene["load"], "protocol": "quasistatic"},
             "solver": {"tol": 1e-9}})
    assert q.status == 0, q.message
    snap = next(e for e in q.events if e["kind"] == "snap")
    assert snap["cause"] == "fold"
    runs = {}
    for tol in (1e-6, 1e-7, 1e-9):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 0, r.message
        assert r.points["residual"].max() <= tol
        seen = [(e["kind"], e.get("end"), round(e["dy"], 6), round(e["P"], 4))
                for e in r.events]
        assert len(set(seen)) == len(seen), "a state passed twice: the curve went round"
        bp = [e for e in r.events if e["kind"] == "branch_point"]
        assert len(bp) == 1 and bp[0]["followed"] == "bifurcating"
        assert not [e for e in r.events if e["kind"] in ("fold", "limit_point")
                    and abs(e["dy"] - bp[0]["dy"]) <= 100 * tol]
        k = max(i for i, row in enumerate(r.points.rows)
                if abs(row["dy"] - bp[0]["dy"]) <= 100 * tol)
        assert np.all(np.diff(r.points["dy"][k:]) > 0.0)     # on up to the waypoint
        assert r.points["P"][-1] == pytest.approx(q.points["P"][-1],
                                                  abs=10 * tol * q.points["P"][-1])
        runs[tol] = r
    for tol, r in runs.items():
        assert [(e["kind"], e.get("end")) for e in r.events] == [
            (e["kind"], e.get("end")) for e in runs[1e-9].events]
        for a, b in zip(r.events, runs[1e-9].events):
            assert a["dy"] == pytest.approx(b["dy"], abs=100 * tol)
            assert a["P"] == pytest.approx(b["P"], abs=100 * tol * b["P"])


def test_hinges_pressed_at_nearby_points_off_centre_press_each_at_its_own():
    """A 177.5 deg hinged arch under a held indenter at e/R = -0.0016 (the
    releases tolerance sweep, seed 164): the left hinge presses at dy = 0.015134,
    the right one 1.7e-5 later, with P 2.3e-3 higher. At tol 1e-6 an angle margin
    of 100 tol pressed the right hinge at the left's point. Independent check:
    tol 1e-9, where that margin is 1e-7 and the right end's own event locates
    its press; each press's dy and P at tol 1e-6 agree with it to 100 tol."""
    scene = {"arch": {"phi_deg": 177.49762172037606}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.03], "offset": -0.0016409042928924144,
                      "indenter": "held"}}

    def presses(tol):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 0, r.message
        return {e["end"]: e for e in r.events if e["kind"] == "end_pressed"}

    loose, tight = presses(1e-6), presses(1e-9)
    assert tight["right"]["P"] - tight["left"]["P"] > 1e-3      # two points of their own
    for end in ("left", "right"):
        assert loose[end]["dy"] == pytest.approx(tight[end]["dy"], abs=100 * 1e-6)
        assert loose[end]["P"] == pytest.approx(tight[end]["P"], abs=100 * 1e-6)


def test_of_two_hinges_near_their_press_the_one_whose_event_is_located_presses():
    """A 178.2 deg hinged arch under a held indenter at e/R = 0.0009 (the deep
    hinged tolerance sweep, seed 214): the right hinge presses at dy = 0.0110664,
    the left one 6.5e-6 later in dy and 8.9e-4 in P. The substrate's gap is one
    function of the whole arch, so its event names no end; at tol 1e-6 both ends
    were within the 100 tol angle margin of pi where the right end's press was
    located, and the ends' order chose the left, pressed 6.5e-6 before its own
    point. Now the end nearest its own root presses. Independent check: tol
    1e-9, where the margin is 1e-7; the same order, and each press's dy and P at
    1e-6 agree with it to 100 tol (the left's to 8.9e-4 in P, its own point)."""
    scene = {"arch": {"phi_deg": 178.16775528543576}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.03], "offset": 0.0008704030818127128,
                      "indenter": "held"}}

    def presses(tol):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 0, r.message
        return [e for e in r.events if e["kind"] == "end_pressed"]

    loose, tight = presses(1e-6), presses(1e-9)
    assert [e["end"] for e in tight] == [e["end"] for e in loose] == ["right", "left"]
    assert tight[1]["P"] - tight[0]["P"] > 5e-4              # two points of their own
    for a, b in zip(loose, tight):
        assert a["dy"] == pytest.approx(b["dy"], abs=100 * 1e-6)
        assert a["P"] == pytest.approx(b["P"], abs=100 * 1e-6)
