"""An end that lifts off under a held indenter: the arch on one foot (full_arch.py).

A held indenter pins the load point, so an arch whose far end's contact force
returns to zero can stand on its other foot: the lifted rod carries no force and
keeps its natural shape, turned with the load point's tangent. The checks are
independent of the shooting equations that found the states:

* statics: the lifted rod is a circular arc of curvature phi (no force, no
  moment); the loaded rod has no moment at the foot and none at the load point,
  so the foot's force lies along the chord from the foot to the load point;
* virtual work along the one-foot branch, with the energy from the shapes;
* the fold: on two feet the end would pull on the substrate as the push goes on,
  and on one its tip rises only with the push undone;
* the discrete chain, which knows no such rule: it lifts the same end and its
  force falls away (the jump).
"""
import pathlib

import numpy as np
import pytest

from elastica_bvp import run
from elastica_bvp.numerics.continuation import Continuation, tangent

from test_folding import _virtual_work_gap

TOL = 1e-8
# deep, off-centre (the load nearer the right end), low friction, held: the far
# (left) end's contact force returns to zero at dy ~ 0.041, P ~ 1.6
LIFT = {"arch": {"phi_deg": 150.0}, "ends": {"support": "friction", "mu": 0.15},
        "load": {"path": [0.0, 0.1], "offset": 0.4, "indenter": "held"},
        "solver": {"tol": TOL}}


@pytest.fixture(scope="module")
def lifted():
    return run(LIFT)


def _rate(p, v, t, name):
    return float(p.gradient(v, name) @ (t * p.scale))


def _one_foot_branch(r, end="left", steps=6):
    """The states of the one-foot branch from the lift-off, the tip rising: found
    here by a continuation of their own, oriented by the tip's height."""
    prob, u = r._states[-1]                     # the lift-off point, on two feet
    up, v = prob.switch_lifted(u, end)
    e = np.zeros(len(v))
    e[-1] = 1.0
    t = tangent(up, v, e / up.scale)
    if _rate(up, v, t, f"lift_{end}") < 0:
        t = -t
    eng = Continuation(up, v, t * up.scale, tol=TOL, ds=0.02, ds_min=1e-10, ds_max=0.05)
    out = []
    for _ in range(steps):
        out.append(eng.step().point.u)
    return up, out


def test_the_lift_off_is_a_fold_and_the_arch_jumps(lifted):
    r = lifted
    kinds = [(e["kind"], e.get("end"), e.get("at")) for e in r.events]
    assert ("lift_off", "left", None) in kinds and ("fold", "left", "lift-off") in kinds
    lift = next(e for e in r.events if e["kind"] == "lift_off")
    assert lift["followed"] and lift["fy"] == pytest.approx(0.0, abs=100 * TOL * lift["P"])
    assert max(r.points["residual"]) <= TOL
    # the models' own tangents at the lift-off point: on two feet, going on, the left
    # end would pull (its f_y falls below 0); on one foot its tip rises only as dy falls
    prob, u = r._states[-1]
    e = np.zeros(len(u))
    e[-1] = 1.0
    t2 = tangent(prob, u, e / prob.scale)
    assert t2[-1] > 0 and _rate(prob, u, t2, "fy_left") < 0
    up, v = prob.switch_lifted(u, "left")
    t1 = tangent(up, v, e / up.scale)
    assert _rate(up, v, t1, "lift_left") * t1[-1] < 0
    # the jump's search went along the one-foot branch, whose force falls to zero
    # before any landing: the arch would hang from the indenter and swing about it
    assert r.status == -2 and "hangs from the held indenter" in r.message
    # and it says what can follow it (solver.dead_end = "chain": test_handoff)
    assert r.message.endswith("solver.dead_end = 'chain' follows it on with the discrete "
                              "chain.")
    # the run says it included the rule (runner.py's effects)
    assert sum("then on one foot" in x for x in r.effects["included"]) == 2
    search = r.unstable[-1].rows
    assert all(row["state_left"] == "lifted" for row in search)
    # the tip's height, in the rows, rises from the substrate along the search
    lifts = [row["lift_left"] for row in search]
    assert lifts[0] == pytest.approx(0.0, abs=TOL)         # the search starts at the lift-off
    assert all(b > a for a, b in zip(lifts, lifts[1:]))
    assert search[-1]["P"] == pytest.approx(0.0, abs=100 * TOL * lift["P"])


def test_on_one_foot_the_arch_is_in_balance(lifted):
    up, states = _one_foot_branch(lifted)
    phi = up.phi
    heights = []
    for v in states:
        o = up.observe(v)
        assert up.verified_residual(v) <= TOL
        assert o["fx_left"] == 0.0 or abs(o["fx_left"]) <= TOL * up.fh
        seg = up._segments(v, 401, 1e-12)
        # the lifted rod (from the load point to the tip): a circle of radius 1/phi,
        # from the circumradius of sampled triples
        _, _, x, y = seg["left"]
        p = np.stack([x, y], axis=1)[::20]
        a, b, c = p[:-2], p[1:-1], p[2:]
        ab, bc, ca = (np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1),
                      np.linalg.norm(a - c, axis=1))
        cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
        np.testing.assert_allclose(2 * cross / (ab * bc * ca), phi, rtol=1e-6)
        # its tip is above the substrate, by the height the model reports
        assert y[-1] == pytest.approx(o["lift_left"], abs=1e-9) and y[-1] > 0
        assert np.min(y) > -1e-12
        heights.append(y[-1])
        # the loaded rod: the foot's force along the chord to the load point
        _, _, xr, yr = seg["right"]
        chord = np.array([xr[0] - xr[-1], yr[0] - yr[-1]])      # foot -> load point
        # on the rod at the foot; f_x is outward, which is +x at the right end
        f = np.array([o["fx_right"], o["fy_right"]])
        assert abs(chord[0] * f[1] - chord[1] * f[0]) <= 1e-7 * np.linalg.norm(chord) * \
            np.linalg.norm(f)
        assert _virtual_work_gap(up, v) < 1e-6
    assert np.all(np.diff(heights) > 0)       # the tip rises along the branch


EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "held_lift_off_fold.toml"


def test_the_chain_lifts_the_same_end_and_its_force_falls_away():
    """examples/held_lift_off_fold.toml: this scene with solver.dead_end = "chain".
    The chain (N = 41) takes over at the dead end. Its far (left) end lifts too,
    later (dy ~ 0.053: at the hand-off its contact force is still 0.8 % of P,
    the chain's error), and its force then falls to below a half of the exact
    lift-off force within 0.06 of dy, while the near end stays down: the jump, in
    slow motion at the chain's loading speed."""
    import tomllib
    sc = tomllib.loads(EXAMPLE.read_text())
    assert {k: sc[k] for k in ("arch", "ends")} == {k: LIFT[k] for k in ("arch", "ends")}
    assert {k: sc["load"][k] for k in ("offset", "indenter")} == \
        {k: LIFT["load"][k] for k in ("offset", "indenter")}
    r = run(sc)
    assert r.status == 0 and r.solver["exact_status"] == -2
    off = next(e for e in r.events if e["kind"] == "handoff")
    lift = next(e for e in r.events if e["kind"] == "lift_off")
    assert off["dy"] == pytest.approx(lift["dy"], abs=1e-12)
    rows = [row for row in r.points.rows if row["model"] == "chain"]
    assert rows[0]["dy"] == pytest.approx(off["dy"], abs=1e-9)
    early = [row for row in rows if row["dy"] <= off["dy"] + 0.06]
    assert any(row["state_left"] == "lifted" for row in early)
    assert all(row["state_right"] != "lifted" for row in early)
    assert min(row["P"] for row in early) < 0.5 * off["P"]


def test_under_a_free_indenter_the_lift_off_ends_the_run():
    """Free indenter (no horizontal hold): at the lift-off the lifting end carries no
    force and the indenter none sideways, so the foot's force is vertical, and the
    moments balance only with the load point straight above the foot. It is (to
    rounding, from the two-foot shapes): the lift-off comes where the load point
    passes over the foot. On one foot the arch is then an inverted pendulum under a
    push that cannot hold it sideways; it tips, and the run ends there."""
    r = run(dict(LIFT, load=dict(LIFT["load"], indenter="free", offset=0.385),
                 arch={"phi_deg": 145.9}, ends={"support": "friction", "mu": 0.5}))
    assert r.status == 1 and "tip over the free indenter" in r.message
    assert not any("on one foot" in x for x in r.effects["included"])
    prob, u = r._states[-1]
    o = prob.observe(u)
    end = r.events[-1]["end"]
    foot = "right" if end == "left" else "left"
    assert o[f"fy_{end}"] == pytest.approx(0.0, abs=100 * TOL * o["P"])
    seg = prob._segments(u, 101)
    x_foot, x_load = seg[foot][2][-1], seg[foot][2][0]
    assert x_load == pytest.approx(o["x_p"], abs=1e-12)
    assert abs(x_load - x_foot) <= 1e-6 * prob.a


def test_under_collocation_the_lift_off_ends_the_run_where_shooting_finds_it():
    """Collocation holds both feet down (full_arch_collocation.py): on the same
    scene it finds the lift-off at the shooting run's point, to 10 tol, and the
    run ends there (status 1), saying why and that shooting goes on."""
    sh = run(LIFT)
    co = run(dict(LIFT, solver={"tol": TOL, "method": "collocation"}))
    assert co.status == 1 and "Collocation does not follow an end off" in co.message
    up_sh = next(e for e in sh.events if e["kind"] == "lift_off")
    up_co = co.events[-1]
    assert up_co["kind"] == "lift_off" and up_co["end"] == up_sh["end"] == "left"
    assert up_co["dy"] == pytest.approx(up_sh["dy"], abs=10 * TOL)
    assert up_co["P"] == pytest.approx(up_sh["P"], rel=10 * TOL)
    assert not any("on one foot" in x for x in co.effects["included"])
    assert any(x.startswith("one foot after a lift-off: not under") for x in co.effects["excluded"])
    assert set(co.points["method"]) == {"collocation"} and max(co.points["residual"]) <= TOL


def test_the_lifted_tip_touches_down_where_it_lifted():
    """Frictionless ends, held indenter, 140 deg: the arch sways, and the right end
    lifts off at dy ~ 0.046 (a fold, as above). Started on its one-foot branch
    below the lift-off and pushed on (that branch is the fold's unstable half;
    without friction modes the driver walks it, which is all the test needs), the
    tip comes down again (``touch_down``) and stands there. The touch-down, located
    where the tip's height vanishes on one foot, is the lift-off point, located
    where the end's force vanished on two feet: the two geometries meet there. On
    two feet the end lifts again at once, and the arch jumps, as in the run."""
    from elastica_bvp.protocol import Driver
    r = run({"arch": {"phi_deg": 140.0}, "ends": {"support": "frictionless"},
             "load": {"path": [0.0, 0.1]}, "solver": {"tol": TOL}})
    lift = next(e for e in r.events if e["kind"] == "lift_off")
    assert lift["end"] == "right" and ("fold", "lift-off") in [(e["kind"], e.get("at"))
                                                               for e in r.events]
    up, states = _one_foot_branch(r, "right", steps=3)
    v = states[2]
    dy1 = up.observe(v)["dy"]
    assert dy1 < lift["dy"] - 1e-3
    drv = Driver(up, [dy1, lift["dy"] + 0.005], TOL).run(start=(up, v))
    kinds = [(e["kind"], e.get("end")) for e in drv.events]
    assert kinds[:3] == [("touch_down", "right"), ("lift_off", "right"), ("fold", "right")]
    down = drv.events[0]
    assert down["dy"] == pytest.approx(lift["dy"], abs=10 * TOL)
    assert down["P"] == pytest.approx(lift["P"], rel=10 * TOL)
    assert down["dx"] == pytest.approx(lift["dx"], abs=10 * TOL)
    rows = [row for row in drv.points if row["dy"] < down["dy"] - 1e-9]
    assert rows and all(row["state_right"] == "lifted" for row in rows)
    assert max(row["residual"] for row in drv.points) <= TOL


@pytest.mark.parametrize("ends, indenter, method, why", [
    ({"support": "friction", "mu": 0.5}, "held", "shooting", None),
    ({"support": "frictionless"}, "held", "shooting", None),
    ({"support": "friction", "mu": 0.5}, "free", "shooting", "tip over the free indenter"),
    ({"support": "spring", "k": 10.0}, "held", "shooting", None),
    ({"support": "friction", "mu": 0.5}, "held", "collocation", "Collocation does not"),
])
def test_which_model_follows_an_end_off_the_substrate(ends, indenter, method, why):
    """The rule behind the lift-off's message (FullArch.why_not_lift): one foot only
    under a held indenter, for a tip standing free (friction, frictionless, or on
    a spring, which pulls it on), and on shooting; otherwise the run ends there
    saying which of these stops it."""
    from elastica_bvp.runner import build_model
    from elastica_bvp.scene import load_scene
    scene = load_scene({"arch": {"phi_deg": 150.0}, "ends": ends,
                        "load": {"path": [0.0, 0.1], "offset": 0.2, "indenter": indenter},
                        "solver": {"method": method}})
    model = build_model(scene)[0]
    for end in ("left", "right"):
        got = model.why_not_lift(end)
        assert (got is None) if why is None else (why in got)
        assert model.can_lift(end) == (why is None)


# spring ends (k = 1), off centre, held: the far (left) end lifts at dy ~ 0.036 and
# its spring pulls the lifted tip on; the near end rolls at ~0.075
SPRING_LIFT = {"arch": {"phi_deg": 150.0}, "ends": {"support": "spring", "k": 1.0},
               "load": {"path": [0.0, 0.07], "offset": 0.4, "indenter": "held"},
               "solver": {"tol": TOL}}


def _moment_about_load_point(p, v):
    """The substrate's forces' moment about the load point (the indenter's P and Q
    act there), from dense DOP853 shapes and the reported forces, relative to the
    forces' size: zero in balance."""
    from test_folding import _dense_arms
    o = p.observe(v)
    arms = _dense_arms(p, v)
    load = arms["right"][1][0]
    m = 0.0
    for end, out in (("right", 1.0), ("left", -1.0)):
        r = arms[end][1][-1] - load                       # to the tip (foot or lifted)
        fx, fy = out * o[f"fx_{end}"], o[f"fy_{end}"]     # substrate coordinates
        m += r[0] * fy - r[1] * fx
    return abs(m) / (1.0 + o["P"])


def test_a_lifted_spring_end_is_pulled_on_by_its_spring():
    """Where the left spring end's contact force returns to zero under the push,
    the spring holds its tip: no fold (the one-foot branch goes on with the push,
    by both models' tangents), and the arch goes on on one foot. On that branch,
    checked apart from the equations solved: virtual work (the springs' work on
    both tips); on dense DOP853 shapes, the lifted tip above the substrate by the
    reported height, the left spring's force -k times that tip's displacement, and
    the moments of the substrate's forces about the load point in balance."""
    r = run(SPRING_LIFT)
    assert r.status == 0, r.message
    kinds = [(e["kind"], e.get("end")) for e in r.events]
    assert kinds[0] == ("lift_off", "left") and ("fold", "left") not in kinds
    lift = r.events[0]
    assert lift["followed"] and abs(lift["fy"]) <= 100 * TOL * lift["P"]
    i = next(i for i, row in enumerate(r.points.rows) if row["state_left"] == "lifted")
    prob, u = r._states[i - 1]
    e = np.zeros(len(u))
    e[-1] = 1.0
    t2 = tangent(prob, u, e / prob.scale)       # on two feet the left end would pull
    assert t2[-1] > 0 and _rate(prob, u, t2, "fy_left") < 0
    up, v = prob.switch_lifted(u, "left")       # on one foot its tip rises with the push
    t1 = tangent(up, v, e / up.scale)
    assert _rate(up, v, t1, "lift_left") * t1[-1] > 0
    from test_folding import _dense_arms
    one_foot = [(p, w) for p, w in r._states[i:] if p.modes["left"] == "lifted"]
    assert len(one_foot) >= 5
    for p, w in one_foot:
        o = p.observe(w)
        assert _virtual_work_gap(p, w) <= 1e-6, o["dy"]
        assert _moment_about_load_point(p, w) <= 1e-7, o["dy"]
        tip = _dense_arms(p, w)["left"][1][-1]
        assert tip[1] == pytest.approx(o["lift_left"], abs=1e-9) and tip[1] > 0
        dx_tip = -tip[0] - p.x0          # the left end: outward is -x
        assert o["fx_left"] == pytest.approx(-p.supports["left"].k * dx_tip, abs=1e-7)
    heights = [p.observe(w)["lift_left"] for p, w in one_foot]
    assert np.all(np.diff(heights) > 0)


def test_a_soft_spring_end_s_lift_off_is_a_fold_and_the_snap_lands_on_one_foot():
    """With softer springs (k = 0.3) the same arch's lift-off is a fold: on one foot
    the tip rises only as the push is undone. The snap's search goes along the
    one-foot branch and lands on it, at the same dy with a lower force: the
    landing and the rows after it balance virtual work, the tip stays up."""
    r = run(dict(SPRING_LIFT, ends={"support": "spring", "k": 0.3},
                 load=dict(SPRING_LIFT["load"], path=[0.0, 0.05])))
    assert r.status == 0, r.message
    kinds = [(e["kind"], e.get("end")) for e in r.events]
    assert kinds[:3] == [("lift_off", "left"), ("fold", "left"), ("snap", None)]
    snap = r.events[2]
    assert snap["P_after"] < snap["P_before"]
    landed = [(p, w) for p, w in r._states if p.modes["left"] == "lifted"]
    assert landed and landed[0][0].observe(landed[0][1])["dy"] == pytest.approx(
        snap["dy_snap"], abs=10 * TOL)
    for p, w in landed:
        assert _virtual_work_gap(p, w) <= 1e-6
        assert p.observe(w)["lift_left"] > 0


@pytest.mark.parametrize("offset", [0.53, -0.53, 0.515])
def test_a_load_beyond_a_foot_lifts_the_far_end_as_the_push_begins(offset):
    """Under a free indenter (Q = 0) the arch's balance of moments about its near foot
    needs the far end to pull once the load point lies beyond that foot: at 150 deg
    the feet stand at x = +-R sin(Phi) = +-R/2, and the load point at R sin(e/R),
    beyond them from e/R = pi/6 = 0.5236. There the far end lifts at dy = 0 and the
    run says why, in the scene's own numbers; the near end, its f_y zero there too
    but rising, does not lift. Just inside, the arch is pushed first."""
    phi = np.radians(150.0)
    r = run({"arch": {"phi_deg": 150.0}, "ends": {"support": "friction", "mu": 0.3},
             "load": {"path": [0.0, 0.1], "offset": offset, "indenter": "free"},
             "solver": {"tol": TOL}})
    R = 1.0 / phi
    near, far = ("right", "left") if offset > 0 else ("left", "right")
    lift = next(e for e in r.events if e["kind"] == "lift_off")
    assert r.status == 1 and lift["end"] == far
    # the near foot takes the push: its f_y rises from zero, and it stays down
    assert [e["end"] for e in r.events if e["kind"] == "lift_off"] == [far]
    assert max(r.points["residual"]) <= TOL
    if abs(np.sin(offset)) > np.sin(phi):           # beyond the near foot
        assert lift["dy"] == pytest.approx(0.0, abs=TOL) and lift["P"] <= 100 * TOL
        x_p, foot = R * np.sin(offset), np.sign(offset) * R * np.sin(phi)
        assert (f"The load point (x = {x_p:.4g}) lies beyond the {near} foot "
                f"(x = {foot:.4g})") in r.message
        assert f"lifts the {far} end at once" in r.message
    else:                                           # inside: pushed, then it lifts
        assert lift["dy"] > 1e-4 and lift["P"] > 0.01 and "beyond" not in r.message


# a snap's search that lifts an end on the way: 152 deg, the load nearer the left end,
# held. The left end slips in unstably at dy ~ 0.095; along the jump's search the
# right end slips out, then its contact force returns to zero and the search goes
# on on the left foot, until that foot's force returns to zero too (the arch would
# hang from the indenter: -2)
LIFT_IN_SEARCH = {"arch": {"phi_deg": 152.0}, "ends": {"support": "friction", "mu": 0.28},
                  "load": {"path": [0.0, 0.3], "offset": -0.4, "indenter": "held"},
                  "solver": {"tol": TOL}}


def test_a_snap_s_search_lifts_an_end_and_goes_on_on_one_foot():
    r = run(LIFT_IN_SEARCH)
    kinds = [(e["kind"], e.get("end"), e.get("during"), e.get("followed")) for e in r.events]
    assert ("lift_off", "right", "snap", True) in kinds
    assert kinds[-1][:3] == ("lift_off", "left", "snap")
    assert r.status == -2 and "hangs from the held indenter" in r.message
    search = next(b for b in r.unstable if any(row["state_right"] == "lifted" for row in b.rows))
    rows = search.rows
    assert max(row["residual"] for row in rows) <= TOL
    k = next(i for i, row in enumerate(rows) if row["state_right"] == "lifted")
    assert k > 0 and rows[k - 1]["fy_right"] == pytest.approx(0.0, abs=100 * TOL * rows[k - 1]["P"])
    one_foot = rows[k:]
    assert all(row["state_right"] == "lifted" for row in one_foot) and len(one_foot) >= 3
    phi = np.radians(152.0)
    x0, z_p0 = np.sin(phi) / phi, (np.cos(-0.4) - np.cos(phi)) / phi
    for row in one_foot:
        # the lifted tip stays above the substrate; the foot carries the whole load
        assert row["lift_right"] >= -TOL
        assert row["fy_left"] == pytest.approx(row["P"], abs=100 * TOL * max(row["P"], 1.0))
        # statics the shooting does not impose: the lifted rod carries nothing, so
        # the loaded rod has no moment at either end, and the foot's force lies along
        # the chord from the foot to the load point
        chord = np.array([row["x_p"] + x0 + row["dx_left"], z_p0 - row["dy"]])
        f = np.array([-row["fx_left"], row["fy_left"]])       # f_x is outward: -x at the left
        assert abs(chord[0] * f[1] - chord[1] * f[0]) <= 1e-6 * np.linalg.norm(chord) * \
            max(np.linalg.norm(f), 1.0)
    # the search ends where the foot's force returns to zero as well
    assert one_foot[-1]["P"] == pytest.approx(0.0, abs=1e-6 * rows[0]["P"])
