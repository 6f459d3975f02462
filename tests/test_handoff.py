"""solver.dead_end = "chain": where quasi-statics has no answer, the run hands its last
equilibrium to the discrete chain and follows the rest of the path dynamically.

Checked against independent sources: the chain's own dynamics (the hand-off's
relaxed state is the state the chain reaches by itself), the exact elastica (the
chain's force within its discretisation error), and Amontons-Coulomb at every
settled chain state."""
import math
import pathlib

import numpy as np
import pytest

from elastica_bvp import load_scene, run
from elastica_bvp.chain.dynamics import ChainRun, Options
from elastica_bvp.handoff import _standing
from elastica_bvp.runner import DEAD_END_ADVICE

PHI = 110.0
# the seed-1 free-indenter dead end: the near end slips first (mu below its peak
# |fx/fy| = 0.390), the jump ends with both ends slipping, no landing (-2)
DEAD = {"arch": {"phi_deg": PHI}, "ends": {"support": "friction", "mu": 0.38},
        "load": {"path": [0.0, 0.11], "offset": 0.077, "indenter": "free"}}


def test_the_relaxed_hand_off_is_the_state_the_chain_reaches_by_itself():
    """Lay a 21-node chain on the exact shape of a pinned, off-centre arch and relax it:
    it must be the equilibrium the chain's own damped dynamics settle to at that dy,
    to the settle tolerance, however differently it was reached."""
    n, settle = 21, 1e-8
    offset = 0.1 * math.radians(PHI)          # s_e = 0.1: on a node of the 21-node chain
    exact = {"arch": {"phi_deg": PHI}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.05], "offset": offset}}
    r = run(exact)
    assert r.status == 0
    chained = dict(exact, solver={"model": "chain"},
                   chain={"nodes": n, "settle": settle, "damping": 4.0})
    dyn = run(chained)
    assert dyn.status == 0 and dyn.points.rows[-1]["settled"]
    scene = load_scene(chained)
    sim = ChainRun(scene, Options(**scene.chain))
    assert abs(sim.s_c - scene.s_e) < 1e-12
    row = r.points.rows[-1]
    model, u = r._states[-1]
    x, y = model.shape(u, 2001)
    z = sim.configuration(x, y, row["dy"], row["x_p"] - r.points.rows[0]["x_p"],
                          _standing(row))
    z, balance, relaxed = sim.relax(z, row["dy"])
    assert relaxed and balance < 1e-9
    z_dyn = dyn._states[-1][1]
    P = dyn.points.rows[-1]["P"]
    # the settled state is out of balance by at most settle (relative to max(P, the
    # force scale)); through the arch's softest stiffness, of order its own P / dy,
    # that is a position error of settle max(P, fscale) dy / P
    assert np.max(np.abs(z - z_dyn)) < settle * max(P, sim.fscale) * row["dy"] / P
    F = sim._forces(z, np.zeros(n, dtype=complex))[0]
    assert F[sim.c].imag == pytest.approx(P, rel=1e-5)


@pytest.mark.parametrize("stretch", [1e6, 1e8])
def test_the_chain_laid_on_the_exact_shape_converges_to_the_exact_elastica(stretch):
    """Relaxed at N = 41 and 81 with stiff springs (EA = 1e6), the chain's force
    extrapolates (Richardson, O(a^2)) to the exact P: what is left is the finite
    stretching, 0.43 % at EA = 1e4 (the same extrapolation), so 4e-5 here, and
    the O(a^4) remainder. At EA = 1e8 the forces are rounded to ~1e-8 of P, above
    relax's own tol: Newton stops at that floor instead of failing."""
    offset = 0.1 * math.radians(PHI)
    exact = {"arch": {"phi_deg": PHI}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.05], "offset": offset}}
    r = run(exact)
    row = r.points.rows[-1]
    model, u = r._states[-1]
    x, y = model.shape(u, 4001)
    P = {}
    for n in (41, 81):
        scene = load_scene(dict(exact, solver={"model": "chain"},
                                chain={"nodes": n, "stretch": stretch}))
        sim = ChainRun(scene, Options(**scene.chain))
        z = sim.configuration(x, y, row["dy"], row["x_p"] - r.points.rows[0]["x_p"],
                              _standing(row))
        z, balance, relaxed = sim.relax(z, row["dy"])
        assert relaxed
        P[n] = sim._forces(z, np.zeros(n, dtype=complex))[0][sim.c].imag
    assert abs(P[81] / row["P"] - 1) > 1e-3          # the chain alone is further off
    assert (4 * P[81] - P[41]) / 3 == pytest.approx(row["P"], rel=2e-4)


@pytest.fixture(scope="module")
def handed():
    return run(dict(DEAD, solver={"dead_end": "chain"}, chain={"nodes": 51}))


def test_a_dead_end_is_handed_to_the_chain_and_the_path_completes(handed):
    stop = run(DEAD)
    assert stop.status == -2
    r = handed
    assert r.status == 0 and r.solver["exact_status"] == -2
    # the stop names the option; the hand-off's message carries the stop's reason
    assert stop.message.endswith(DEAD_END_ADVICE)
    assert "solver.dead_end = 'chain'" in r.message
    assert stop.message.removesuffix(DEAD_END_ADVICE) in r.message
    rows = r.points.rows
    k = len(stop.points)
    # the exact part is the stopped run's, row for row; everything after is the chain's
    assert [row["P"] for row in rows[:k]] == pytest.approx(list(stop.points["P"]), rel=1e-12)
    assert all(row["model"] != "chain" for row in rows[:k])
    assert all(row["model"] == "chain" for row in rows[k:]) and len(rows) > k
    assert max(row["residual"] for row in rows[:k]) <= r.scene.tol
    (h,) = [e for e in r.events if e["kind"] == "handoff"]
    assert h["dy"] == rows[k - 1]["dy"] and h["exact_status"] == -2 and h["relaxed"]
    # the chain starts within its discretisation error of the exact state (N = 51)
    assert h["P_chain"] == pytest.approx(h["P"], rel=0.02)
    assert rows[-1]["dy"] == pytest.approx(0.11) and rows[-1]["settled"]
    assert rows[-1]["residual"] < r.scene.chain["settle"]
    assert all(e["model"] == "chain" for e in r.events[r.events.index(h) + 1:])
    s = r.summary()
    assert s["chain_points"] == len(rows) - k and s["max_residual"] <= r.scene.tol
    assert r.solver["handoff_dy"] == h["dy"] and "chain" in r.solver["methods_used"]
    assert any("at the dead end, the discrete chain" in e for e in r.effects["included"])


def test_every_settled_chain_state_after_the_hand_off_obeys_friction(handed):
    mu = DEAD["ends"]["mu"]
    settled = [row for row in handed.points.rows if row.get("settled")]
    assert settled
    for row in settled:
        for end in ("left", "right"):
            assert row[f"fy_{end}"] > 0
            # a settled end is at rest: static friction must hold it
            assert abs(row[f"fx_{end}"]) <= mu * row[f"fy_{end}"] * (1 + 1e-3)


def test_the_shapes_and_figures_of_a_handed_run(handed, tmp_path):
    from elastica_bvp.result import write_outputs
    x, y = handed.shapes(0.11)
    assert len(x) == 51 and abs(y[0]) < 1e-3 and abs(y[-1]) < 1e-3
    x0, _ = handed.shapes(0.05)
    assert len(x0) > 51          # an exact state, sampled
    out = write_outputs(handed, tmp_path / "out")
    assert (out / "force.png").stat().st_size > 0
    # the shapes figure says which shapes are the chain's: those at rows of the chain
    from elastica_bvp.plots import shapes_figure
    ax = shapes_figure(handed).axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    dy_h = next(e["dy"] for e in handed.events if e["kind"] == "handoff")
    at = [float(t.split("= ")[1].split(" ")[0]) for t in labels]
    assert at[0] == 0.0 and labels[0].startswith(r"$\Delta_y/L$ = 0 (")
    assert [t.endswith(", chain)") for t in labels] == [a > dy_h for a in at]
    assert "discrete chain" in ax.get_title() and "exact elastica" in ax.get_title()


def test_a_hand_off_without_balance_says_so(monkeypatch):
    """If Newton finds no balance of the chain near the exact state (here: it is given
    no iterations), the chain starts from the laid-on shape, and the event, the run's
    message and the CLI say by how much it is out of balance."""
    import functools
    monkeypatch.setattr(ChainRun, "relax", functools.partialmethod(ChainRun.relax, iters=0))
    r = run(dict(DEAD, solver={"dead_end": "chain"}, chain={"nodes": 21}))
    (h,) = [e for e in r.events if e["kind"] == "handoff"]
    assert not h["relaxed"]
    # the laid-on chain (springs at rest length, ends moved) is far from balance
    assert h["balance"] > 1e-2
    assert f"starting out of balance by {h['balance']:.2e}" in r.message
    # the chain still settles at the waypoints, with its own evidence
    assert r.status == 0 and r.points.rows[-1]["settled"]
    assert r.points.rows[-1]["residual"] < r.scene.chain["settle"]


def test_a_run_without_a_dead_end_is_unchanged_and_says_the_chain_was_not_used():
    sc = {"arch": {"phi_deg": PHI}, "ends": {"support": "friction", "mu": 0.4},
          "load": {"path": [0.0, 0.05]}}
    a, b = run(sc), run(dict(sc, solver={"dead_end": "chain"}))
    assert a.status == b.status == 0
    assert list(b.points["P"]) == list(a.points["P"])
    assert any("no dead end met" in e for e in b.effects["excluded"])
    assert "chain_points" not in b.summary()


@pytest.mark.parametrize("extra, key", [
    ({"solver": {"dead_end": "dynamics"}}, "solver.dead_end"),
    ({"chain": {"nodes": 51}}, "chain.nodes"),
    ({"solver": {"dead_end": "chain", "model": "chain"}}, "solver.dead_end"),
    ({"solver": {"dead_end": "chain"}, "load": {"path": [0.0, 5.0], "control": "force"}},
     "load.control"),
    ({"solver": {"dead_end": "chain"}, "load": {"path": [0.0, 0.1], "protocol": "arclength"}},
     "load.protocol"),
    ({"solver": {"hand_back": False}}, "solver.hand_back"),
    ({"solver": {"dead_end": "chain", "hand_back": 1}}, "solver.hand_back"),
])
def test_dead_end_options_are_checked(extra, key):
    sc = {"arch": {"phi_deg": PHI}, "ends": {"support": "friction", "mu": 0.4},
          "load": {"path": [0.0, 0.1]}}
    sc.update(extra)
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        load_scene(sc)


# the fold of the free indenter at mu = 0.4 (test_hard_cases): at dy = 0.3985 the far
# end's rolling contact and its tip lead back to each other, and the snap's search
# along the tip's branch finds no landing (-2); a jump must follow
BACK = {"arch": {"phi_deg": PHI}, "ends": {"support": "friction", "mu": 0.4},
        "load": {"path": [0.0, 0.6], "offset": 0.077, "indenter": "free"}}


@pytest.fixture(scope="module")
def back():
    return run(dict(BACK, solver={"dead_end": "chain"}))


def test_after_its_jump_the_chain_hands_the_path_back_to_the_exact_elastica(back):
    """The chain snaps (both ends slip), lands and comes to rest; from there the exact
    elastica follows the rest of the path. Checked against the chain alone
    (hand_back = false) to the end, within the chain's error (~1 % at N = 41, see
    test_chain), against Amontons-Coulomb at every exact row after, and by the
    independent re-check of each exact row."""
    r, tol, mu = back, back.scene.tol, BACK["ends"]["mu"]
    assert r.status == 0 and r.solver["exact_status"] == -2
    kinds = [e["kind"] for e in r.events]
    i_off, i_back = kinds.index("handoff"), kinds.index("handback")
    assert "snap" in kinds[i_off:i_back]
    hb = r.events[i_back]
    # at the fold the far end's contact has rolled back to its tip: the chain's
    # tip is put on the substrate, so that its balance is found and the chain starts
    # within its error of the exact P
    off = r.events[i_off]
    assert off["relaxed"] and off["P_chain"] == pytest.approx(off["P"], rel=0.02)
    rows = r.points.rows
    k = next(j for j, row in enumerate(rows) if row["model"] == "chain")
    kb = next(j for j in range(k, len(rows)) if rows[j]["model"] != "chain")
    assert all(row["model"] != "chain" for row in rows[kb:]) and len(rows) - kb > 10
    assert rows[kb]["dy"] == pytest.approx(hb["dy"], abs=tol)
    assert rows[kb]["P"] == pytest.approx(hb["P"], rel=1e-12)
    assert rows[-1]["dy"] == pytest.approx(0.6, abs=tol)
    assert hb["residual"] <= tol and max(row["residual"] for row in rows[kb:]) <= tol
    # the exact state found is the chain's landing (the guard allows 2a = 10 %)
    assert hb["P"] == pytest.approx(hb["P_chain"], rel=0.02)
    alone = run(dict(BACK, solver={"dead_end": "chain", "hand_back": False}))
    assert all(row["model"] == "chain" for row in alone.points.rows[k:])
    assert "handback" not in [e["kind"] for e in alone.events]
    assert r.points["P"][-1] == pytest.approx(alone.points["P"][-1], rel=0.02)
    for row in rows[kb:]:
        for end in ("left", "right"):
            assert row[f"fy_{end}"] > 0
            assert abs(row[f"fx_{end}"]) <= mu * row[f"fy_{end}"] + 10 * tol
            if row[f"state_{end}"].startswith("slip"):
                assert abs(row[f"fx_{end}"]) == pytest.approx(mu * row[f"fy_{end}"], abs=10 * tol)
    assert "took the path back" in r.message and "full_arch again" in r.model
    assert r.solver["handback_dy"] == [hb["dy"]]
    assert any("the hand-back" in e for e in r.effects["included"])


def test_under_collocation_the_hand_back_goes_on_by_collocation():
    """The dead-end example under solver.method = "collocation": the exact rows
    before the hand-off and after the hand-back are all collocation rows, within
    tol on their own re-check, and within tol on the shooting model's independent
    re-check of the same states (DOP853 on the shooting equations)."""
    from elastica_bvp.elastica.full_arch import FullArch
    import tomllib
    path = pathlib.Path(__file__).parent.parent / "examples" / "dead_end_to_chain.toml"
    sc = tomllib.loads(path.read_text())
    sc["solver"]["method"] = "collocation"
    r = run(sc)
    assert r.status == 0, r.message
    kinds = [e["kind"] for e in r.events]
    assert kinds.index("handoff") < kinds.index("handback")
    exact = [i for i, row in enumerate(r.points.rows) if row["model"] != "chain"]
    k = max(i for i, row in enumerate(r.points.rows) if row["model"] == "chain")
    assert any(i > k for i in exact)
    tol = r.scene.tol
    for i in exact:
        assert r.points.rows[i]["method"] == "collocation"
        assert r.points.rows[i]["residual"] <= tol
        assert FullArch.verified_residual(*r._states[i]) <= tol


def test_a_declined_hand_back_is_said_and_the_chain_goes_on(monkeypatch):
    """Where the exact equilibrium cannot be taken (here: refused by a stand-in),
    the run records why among the chain's events and the chain follows the rest."""
    import elastica_bvp.runner as runner
    monkeypatch.setattr(runner, "back_to_exact", lambda *a: (None, None, "stand-in refusal"))
    r = run(dict(BACK, load=dict(BACK["load"], path=[0.0, 0.45]),
                 solver={"dead_end": "chain"}))
    assert r.status == 0
    (d,) = [e for e in r.events if e["kind"] == "handback_declined"]
    assert d["reason"] == "stand-in refusal" and d["model"] == "chain"
    k = next(j for j, row in enumerate(r.points.rows) if row["model"] == "chain")
    assert all(row["model"] == "chain" for row in r.points.rows[k:])
    assert "handback" not in [e["kind"] for e in r.events]


# a deep hinged arch (examples/pressed_hinges_168_lying.toml): its hinges are pressed
# from dy = 0.0747, and the rod beside each lies on the substrate from dy = 0.2577
DEEP = {"arch": {"phi_deg": 168}, "ends": {"support": "pinned"},
        "load": {"path": [0.0, 0.2, 0.32]}, "solver": {"tol": 1e-8}}


@pytest.fixture(scope="module")
def deep_exact():
    r = run(DEEP)
    assert r.status == 0 and [e["kind"] for e in r.events] == ["end_pressed", "lying_contact"]
    return r


def _chain_on(r, dy, nodes=41, spec=DEEP, slid=0.0):
    """A chain laid on run r's exact state at dy (run r of scene ``spec``), slid
    sideways by ``slid``, and relaxed, at rest, with its row: (scene, sim, z, the
    exact row, the ends' supports)."""
    from elastica_bvp.runner import _support
    (i,) = [k for k, row in enumerate(r.points.rows) if abs(row["dy"] - dy) < 1e-9]
    row, (model, u) = r.points.rows[i], r._states[i]
    scene = load_scene(dict(spec, solver={"dead_end": "chain", "tol": 1e-8},
                            chain={"nodes": nodes}))
    sim = ChainRun(scene, Options(**scene.chain))
    x, y = model.shape(u, 4001)
    z = sim.configuration(x, y, row["dy"], 0.0, _standing(row)) + slid
    z, _, relaxed = sim.relax(z, row["dy"])
    assert relaxed
    rest = np.zeros(nodes, dtype=complex)
    F, N = sim._forces(z, rest)
    sim._last = (F, N, np.zeros(nodes), sim._dmin)      # as after a time step
    sim.record(z, rest, row["dy"])
    return scene, sim, z, row, {e: _support(getattr(scene, e)) for e in ("left", "right")}


@pytest.mark.parametrize("dy, geometry", [(0.2, "pressed"), (0.32, "lying")])
def test_the_hand_back_finds_a_pressed_or_lying_hinge_from_the_chain(deep_exact, dy, geometry):
    """Lay the chain on the exact state of pressed hinges (dy = 0.2) and of hinges with
    the rod lying beside them (dy = 0.32), relax it, and hand it back: Newton, started
    from the chain, must find the exact run's own state at that dy (the chain is
    only its start, so P to the solver's tol) in the exact run's geometry. The chain's
    P is O(a) off here (5 % at N = 41: a pressed hinge's moment), and where the exact
    rod leaves the substrate is within two node spacings of the chain's last node on
    it: the nodes next to the leaving point may lie either side of it, and the
    chain's own O(a) error beside a hinge (at N = 41 it is 1.02 a off; at N = 81, a/25)."""
    from elastica_bvp.handoff import back_to_exact
    scene, sim, z, row, sups = _chain_on(deep_exact, dy)
    m, u, ev = back_to_exact(scene, sim, z, dy, sups)
    assert m is not None, ev
    assert ev["geometry"] == {"left": geometry, "right": geometry}
    assert ev["P"] == pytest.approx(row["P"], rel=10 * scene.tol)
    assert abs(ev["P_chain"] / row["P"] - 1) > 10 * scene.tol     # not the chain's
    assert ev["residual"] <= scene.tol
    if geometry == "lying":
        for end, sign in (("right", 1), ("left", -1)):
            assert ev[f"s_contact_{end}"] == pytest.approx(sign * row["s_contact"], abs=1e-7)
            assert abs(ev[f"s_contact_{end}"] - ev[f"s_contact_chain_{end}"]) <= 2 * sim.chain.a
    else:
        assert "s_contact_right" not in ev


@pytest.mark.parametrize("start", ["hinge", "pressed"])
def test_the_hand_back_repairs_a_wrong_first_geometry(deep_exact, monkeypatch, start):
    """Started in the wrong geometry, the hand-back must still find the lying state of
    dy = 0.32: as a hinge (the chain's end angles taken short of pi, no rod seen on
    the substrate) Newton turns the hinges below the substrate, and they are pressed;
    pressed, the rod beside them would dip below it (kappa_end < 0), and it lies."""
    import elastica_bvp.handoff as handoff
    scene, sim, z, row, sups = _chain_on(deep_exact, 0.32)
    monkeypatch.setattr(handoff, "_lying_runs", lambda touching, n: ({}, set()))
    if start == "hinge":
        monkeypatch.setattr(handoff, "_end_angle", lambda z, end: np.pi - 0.1)
    m, u, ev = handoff.back_to_exact(scene, sim, z, 0.32, sups)
    assert m is not None, ev
    assert ev["geometry"] == {"left": "lying", "right": "lying"}
    assert ev["P"] == pytest.approx(row["P"], rel=10 * scene.tol)
    assert ev["s_contact_right"] == pytest.approx(row["s_contact"], abs=1e-7)
    assert ev["s_contact_chain_right"] is None       # the chain was not read for it


def test_end_angles_near_pi_do_not_straddle_the_branch_cut():
    """A pressed hinge's end segments point along the substrate (theta = pi): one just
    above, one just below -pi in np.angle's terms. The extrapolated angle must be pi
    plus the half turn, not pi - 2 pi."""
    from elastica_bvp.handoff import _end_angle, _end_curvature
    a, k = 0.05, 0.4                     # two segments turning by a k, ending at pi + d
    for d in (-1e-3, 0.0, 1e-3):
        th = np.array([np.pi + d - a * k, np.pi + d])        # the last two segments
        seg = a * np.exp(-1j * th)                           # clockwise from +x
        z = np.concatenate([[0.0], np.cumsum(seg)])
        assert _end_angle(z, "right") == pytest.approx(np.pi + d + 0.5 * a * k, abs=1e-12)
        assert _end_curvature(z, "right", a) == pytest.approx(k, rel=1e-9)
        mirrored = -np.conj(z[::-1])
        assert _end_angle(mirrored, "left") == pytest.approx(np.pi + d + 0.5 * a * k, abs=1e-12)


LYING_EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / \
    "deep_snap_lands_lying.toml"
LYING_DYS = (0.600, 0.601, 0.602)


def _lying_scene():
    import tomllib
    sc = tomllib.loads(LYING_EXAMPLE.read_text())
    sc["load"]["path"] = [0.0, *LYING_DYS]
    return sc


@pytest.fixture(scope="module")
def lands_lying():
    """examples/deep_snap_lands_lying.toml, its path ending on three waypoints, with
    the search's rule before ``snap_search.ONTO_SYMMETRIC`` put back: its snap was
    then a dead end (-2), which the chain took (the hand-back tests' scene)."""
    from elastica_bvp import snap_search
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(snap_search, "ONTO_SYMMETRIC", False)
        return run(_lying_scene())


def test_the_deep_snap_lands_on_the_exact_elastica_where_the_chain_lands(lands_lying):
    """The same scene as it runs now: the snap's search comes back along the sway
    to the state where both hinges touch, goes on along the symmetric branch, and
    lands itself, with the rod lying beside both hinges; no dead end, no chain.
    (Its search used to release the one hinge there, go down the symmetric branch
    to P = 0 and stop, -2.) Independent check: the discrete chain, which took that
    dead end, lands on the same branch: at each waypoint after the landing the
    exact P is the chain's hand-back path's, to tol."""
    r = run(_lying_scene())
    assert r.status == 0 and "exact_status" not in r.solver, r.message
    kinds = [e["kind"] for e in r.events]
    assert "handoff" not in kinds and kinds.count("snap") == 1
    snap = r.events[kinds.index("snap")]
    on_search = {(e["kind"], e.get("end")) for e in r.events if e.get("during") == "snap"}
    assert {("lying_contact", "left"), ("lying_contact", "right")} <= on_search
    assert snap["force_drop"] > 100
    for w in LYING_DYS:
        a = next(q for q in r.points.rows if abs(q["dy"] - w) < 1e-9)
        b = next(q for q in lands_lying.points.rows if abs(q["dy"] - w) < 1e-9)
        assert b["model"] != "chain" and a["x_p"] == pytest.approx(0.0, abs=1e-9)
        assert a["P"] == pytest.approx(b["P"], abs=10 * r.scene.tol * b["P"])


def test_a_deep_snap_lands_on_lying_hinges_and_the_exact_elastica_takes_it_back(lands_lying):
    """The deep-hinge sweep's dead end (seed 4; examples/deep_snap_lands_lying.toml,
    with the search's rule before ONTO_SYMMETRIC: see the fixture): 162.6 deg,
    hinged, free indenter, pushed past its force maximum (P ~ 220), where the
    snap found no landing (-2). The chain snaps and lands with the rod lying on
    the substrate beside both hinges, which the exact elastica then takes back,
    lying. Checked independently of the hand-back's own guards: the landing is
    symmetric (the full arch is not told so), where the exact rod leaves the
    substrate is within two node spacings of the chain's last node on it, the
    chain's P within its O(a) error beside a hinge (5 % at N = 41,
    test_the_hand_back_finds_a_pressed_or_lying_hinge_from_the_chain), every exact
    row after is within tol on the re-check, and the path is conservative (hinges,
    a frictionless indenter and substrate): E(0.602) - E(0.600) = int P ddy, by
    Simpson's rule (error ~1e-9 here), to 1e-6."""
    r, dys = lands_lying, LYING_DYS
    assert r.status == 0 and r.solver["exact_status"] == -2, r.message
    kinds = [e["kind"] for e in r.events]
    i_off, i_back = kinds.index("handoff"), kinds.index("handback")
    assert "snap" in kinds[i_off:i_back]
    hb, tol, a = r.events[i_back], r.scene.tol, 2.0 / (r.scene.chain["nodes"] - 1)
    assert hb["geometry"] == {"left": "lying", "right": "lying"}
    assert hb["s_contact_left"] == pytest.approx(-hb["s_contact_right"], abs=1e-7)
    for end in ("left", "right"):
        assert abs(hb[f"s_contact_{end}"] - hb[f"s_contact_chain_{end}"]) <= 2 * a
    assert hb["P"] == pytest.approx(hb["P_chain"], rel=0.05)
    rows = r.points.rows
    kb = next(j for j in range(1, len(rows))
              if rows[j]["model"] != "chain" and rows[j - 1]["model"] == "chain")
    assert all(row["model"] != "chain" for row in rows[kb:])
    assert max(row["residual"] for row in rows[kb:]) <= tol
    E, P = [], []
    for w in dys:
        (i,) = [k for k in range(kb, len(rows)) if abs(rows[k]["dy"] - w) < 1e-9]
        m, u = r._states[i]
        assert m.lying_ends == {"left", "right"}
        E.append(m.energy(u, 4001))
        P.append(rows[i]["P"])
    work = (dys[1] - dys[0]) / 3 * (P[0] + 4 * P[1] + P[2])
    assert E[2] - E[0] == pytest.approx(work, rel=1e-6)


def test_the_hand_back_declines_an_exact_state_that_is_not_the_chain_s(deep_exact):
    """P alone does not tell branches apart. Move the chain's crown 3 a sideways (a
    smooth shift, nil at the hinges): Newton, started from its ends and forces, finds
    the symmetric lying state, at the chain's P, but that is not where the chain is,
    and the hand-back must decline, saying how far apart they are."""
    from elastica_bvp.handoff import SHAPE_MATCH, back_to_exact
    scene, sim, z, row, sups = _chain_on(deep_exact, 0.32)
    s = -1.0 + np.arange(sim.chain.n) * sim.chain.a
    moved = z + 3 * sim.chain.a * (1.0 - s ** 2)
    m, u, why = back_to_exact(scene, sim, moved, 0.32, sups)
    assert m is None and "is not the chain's state" in why
    apart = float(why.split("a node ")[1].split(" away")[0])
    assert apart > SHAPE_MATCH * sim.chain.a
    m, u, ev = back_to_exact(scene, sim, z, 0.32, sups)     # unmoved, it is taken
    assert m is not None and ev["P"] == pytest.approx(row["P"], rel=10 * scene.tol)


def test_the_cli_prints_a_hand_back_s_geometry_and_shape_distance(lands_lying, monkeypatch,
                                                                tmp_path, capsys):
    import elastica_bvp.cli as cli
    import elastica_bvp.runner as runner
    # the CLI imports run when it runs: print the fixture's result instead of rerunning
    monkeypatch.setattr(runner, "run", lambda scene, progress=None: lands_lying)
    assert cli.main(["run", str(LYING_EXAMPLE), "--out", str(tmp_path / "o"), "--quiet",
                     "--no-figures"]) == 0
    (line,) = [x for x in capsys.readouterr().out.splitlines() if "handback to the exact" in x]
    hb = next(e for e in lands_lying.events if e["kind"] == "handback")
    assert "left pinned lying, right pinned lying" in line
    assert f"nodes within {hb['shape_distance']:.2g} of the exact shape" in line


def test_a_search_that_meets_a_contact_on_a_path_breaking_friction_is_a_dead_end(monkeypatch):
    """134.2 deg, mu = 0.0637, centred: past its sway point the left end is stuck
    and the right one slips; at dy = 0.106 the left end reaches its limit too,
    where no mode set obeys friction, and the arch snaps. The snap's search goes
    back along the sway, both ends slipping, to a branch point of the symmetric
    branch (dy = 0.048), and on along that to a landing at 0.106, symmetric with
    both ends slipping (``snap_search.ONTO_SYMMETRIC``).

    Before it did so, the search went on through that point into the sway's
    mirror image, moving the right end back, and ended where the arms touch
    (status 2, its last event path_obeys_friction false); solver.dead_end =
    'chain' takes such a stop as it takes a -2: the chain starts at the search's
    start, snaps, and hands the path back, the exact P within the chain's error
    (~2 %) of its own. That route stands in here for one (the rule put back).

    Independent check of the landing: the chain's dynamics lands with both ends
    stuck after the jump, reloads them to their limits, and from dy = 0.13 on
    the path it hands back is the exact landing's: the same symmetric branch,
    both ends slipping, and the same P at dy = 0.2, to tol."""
    from elastica_bvp import snap_search

    sc = {"arch": {"phi_deg": 134.17588078262088},
          "ends": {"support": "friction", "mu": 0.0637160422451035},
          "load": {"path": [0, 0.2]}, "solver": {"tol": 1e-8}}
    landed = run(sc)
    assert landed.status == 0, landed.message
    bp = [e for e in landed.events if e["kind"] == "branch_point"]
    assert bp[-1]["during"] == "snap" and bp[-1]["rejoined"]
    (snap,) = [e for e in landed.events if e["kind"] == "snap"]
    assert snap["force_drop"] > 2 and sorted(snap["ends_slipping"]) == ["left", "right"]
    monkeypatch.setattr(snap_search, "ONTO_SYMMETRIC", False)
    stop = run(sc)
    assert stop.status == 2 and stop.events[-1]["path_obeys_friction"] is False
    assert "does not obey friction" in stop.message
    r = run(dict(sc, solver={"tol": 1e-8, "dead_end": "chain"}))
    assert r.status == 0 and r.solver["exact_status"] == 2
    (h,) = [e for e in r.events if e["kind"] == "handoff"]
    jump = [e for e in stop.events if e["kind"] == "stick_to_slip"][-1]
    assert h["dy"] == pytest.approx(jump["dy"], abs=1e-12) and h["relaxed"]
    snap = [e for e in r.events if e["kind"] == "snap" and e.get("model") == "chain"]
    assert snap and snap[0]["P_before"] - snap[0]["P_after"] > 3
    (back,) = [e for e in r.events if e["kind"] == "handback"]
    assert back["P"] == pytest.approx(back["P_chain"], rel=0.03)
    assert r.points.rows[-1]["dy"] == pytest.approx(0.2) and r.points.rows[-1]["model"] != "chain"
    for q in (q for q in r.points.rows if q["dy"] > 0.135):
        assert q["state_left"] == q["state_right"] == "slip_out" and q["model"] != "chain"
    a, b = r.points.rows[-1], landed.points.rows[-1]
    assert a["dy"] == pytest.approx(b["dy"], abs=1e-12)
    assert a["P"] == pytest.approx(b["P"], abs=10 * 1e-8 * b["P"])


LOOSE = {"arch": {"phi_deg": 120}, "ends": {"support": "frictionless"},
         "load": {"path": [0.0, 0.2, 0.21], "indenter": "free"},
         "solver": {"tol": 1e-8, "model": "full"}}


def test_a_chain_slid_sideways_is_handed_back_where_it_stands_when_nothing_holds_it():
    """Frictionless ends under a free indenter: nothing holds the arch sideways, so
    a rigid slide changes no force, and the model fixes it by holding the load
    point where it stands. The chain may have slid the arch anywhere on its way.
    Lay the chain on the exact state at dy = 0.2, slide it 3 node spacings, relax
    it, and hand it back: the exact state must stand where the chain does (x_p the
    chain's), with the unslid exact run's P to 10 tol, Q = 0 to tol, and its shape
    the chain's; pushed on to 0.21 from there, its P is the exact run's again and
    the load point stays put. (Held at the push's start, as it had been, the hand-
    back found the unslid state and declined it: a node 3 a from the shape.)"""
    from elastica_bvp.handoff import SHAPE_MATCH, back_to_exact
    from elastica_bvp.numerics.continuation import newton_at_control
    tol = LOOSE["solver"]["tol"]
    r = run(LOOSE)
    assert r.status == 0 and r.events == [], r.message
    (j,) = [k for k, row in enumerate(r.points.rows) if abs(row["dy"] - 0.21) < 1e-12]
    a = 2.0 / 40                                   # the spacing of 41 nodes over 2 L
    scene, sim, z, row, sups = _chain_on(r, 0.2, spec=LOOSE, slid=3 * a)
    assert sim.chain.a == pytest.approx(a)
    chain_x_p = sim.rows[-1]["x_p"] - sim.z0[sim.c].real
    assert chain_x_p == pytest.approx(3 * a, abs=0.1 * a)        # it stays slid
    m, v, ev = back_to_exact(scene, sim, z, 0.2, sups)
    assert m is not None, ev
    o = m.observe(v)
    assert o["x_p"] - m.x_p0 == pytest.approx(chain_x_p, abs=tol)
    assert ev["P"] == pytest.approx(row["P"], rel=10 * tol)
    assert abs(o["Q"]) <= tol * max(1.0, ev["P"]) and ev["residual"] <= tol
    assert ev["shape_distance"] <= SHAPE_MATCH * sim.chain.a
    on = newton_at_control(m.with_modes(), v, 0.21, tol)
    assert on is not None
    o = m.observe(on[0])
    assert o["P"] == pytest.approx(r.points.rows[j]["P"], rel=10 * tol)
    assert o["x_p"] - m.x_p0 == pytest.approx(chain_x_p, abs=tol)
