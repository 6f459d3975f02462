"""Which ends a tip held on the other arm (elastica/tip_on_arm.py) may have: a
rolled spring end's lifted tip now touches too (elastica/spring_tip_on_arm.py),
and the arm it lands on may stand on a clamp or a pressed hinge (its curvature
the unknown there) besides a moment-free end.

Scenes with a hinge or a clamp on the left, where the run used to stop at the
touch: two hinge-spring ones from the deep-hinged sweep
(benchmarks/random_scenes.py --focus pinned --seed 4), and a 160 deg arch
clamped on the left, with a spring or a friction end on the right. Checked
against what the models do not solve for:

* virtual work: the bending energy's rate equals the work of P and of the
  spring on its tip; the frictionless push does none;
* on dense DOP853 shapes: the tip on the other arm at the contact's arc
  length, the arms apart elsewhere, the two arms meeting at the load point,
  the rod flat on the substrate at its rolling contact and the tip in the air,
  and a spring's force -k times the tip's displacement, read off the shape;
* released at the touch, the free arch would put the tip across the arm;
* the conservative loop (a hinge, a spring, no friction) retraces itself;
  the friction end's rows obey friction, read from the rows alone;
* the Jacobian against central differences of the residual.
"""
import copy
import functools
import tomllib
from pathlib import Path

import numpy as np
import pytest

from elastica_bvp import run
from elastica_bvp.elastica.full_arch import FullArch
from elastica_bvp.elastica.spring_tail import FullArchSpringTail
from elastica_bvp.elastica.spring_tip_on_arm import FullArchSpringTipOnArm
from elastica_bvp.elastica.tip_on_arm import FullArchTipOnArm
from elastica_bvp.elastica.tip_on_tail import _tangent
from elastica_bvp.numerics.continuation import newton
from test_folding import _dense_arms, _distance_to_polyline, _signed_side, _virtual_work_gap
from test_held_jacobians import _jacobian_gap, _off

ROOT = Path(__file__).resolve().parent.parent
TOL = 1e-8
HINGE_SPRING = {"left": {"support": "pinned"}, "right": {"support": "spring", "k": 5.0}}
# examples/spring_tip_on_arm.toml (164.4 deg, e/R = 0.842, pushed to dy = 0.42 and
# released): rolls at dy = 0.062, its tip lands on the standing left arm at 0.146
with open(ROOT / "examples" / "spring_tip_on_arm.toml", "rb") as f:
    LOOP = tomllib.load(f)
LOOP.pop("name")
# centred: rolls at 0.060, the left hinge is pressed at 0.168, and the tip lands on
# the pressed arm at 0.234; at 0.237 the spring's rolling contact reaches the hinge
PRESSED = {"arch": {"phi_deg": 161.22681941690064}, "ends": HINGE_SPRING,
           "load": {"path": [0.0, 0.3882253279387737], "indenter": "held"},
           "solver": {"tol": TOL}}
# clamped on the left: the right end rolls at dy = 0.078 (0.080) and its tip lands
# on the left arm at 0.211 (0.186); the spring's is released again at 0.398, on the
# push; the friction end's, pushed to 0.5 and back, on the release at 0.169
MU = 0.3
CLAMPED = {"arch": {"phi_deg": 160.0}, "load": {"path": [0.0, 0.5], "indenter": "held",
                                                 "offset": 0.84}, "solver": {"tol": TOL}}
CLAMP = {"support": "clamped"}
SCENES = {"loop": LOOP, "pressed": PRESSED,
          "clamped_spring": dict(CLAMPED, ends={"left": CLAMP, "right": HINGE_SPRING["right"]}),
          "clamped_friction": dict(CLAMPED, ends={"left": CLAMP, "right": {
              "support": "friction", "mu": MU}}, load=dict(CLAMPED["load"], path=[0, 0.5, 0]))}


def _held(r):
    return [(p, u) for p, u in r._states if isinstance(p, FullArchTipOnArm)]


@functools.lru_cache(maxsize=None)
def _result(name):
    return run(SCENES[name])


@pytest.fixture
def loop():
    return _result("loop")


@pytest.fixture
def pressed():
    return _result("pressed")


@pytest.fixture(params=list(SCENES))
def held(request):
    r = _result(request.param)
    return request.param, r, _held(r)


@pytest.fixture(params=["clamped_spring", "clamped_friction"])
def clamped(request):
    r = _result(request.param)
    return request.param, r, _held(r)


def test_the_spring_tip_is_held_and_released_where_it_landed(loop):
    r = loop
    assert r.status == 0, r.message
    kinds = [(e["kind"], e.get("end"), e.get("ends")) for e in r.events if e["kind"] !=
             "limit_point"]
    assert kinds == [("rolling_contact", "right", None), ("self_contact", "right", "tip on arm"),
                     ("ends_separate", "right", "tip on arm"), ("unroll", "right", None)]
    touch, apart = r.events[1], next(e for e in r.events if e["kind"] == "ends_separate")
    # the touch is the tip's to its location's accuracy (100 tol)
    assert touch["followed"] and touch["where"]["s"][1] == pytest.approx(1.0, abs=100 * TOL)
    # no friction: the release goes back through the same states
    assert apart["dy"] == pytest.approx(touch["dy"], abs=1e-6)
    held = _held(r)
    assert len(held) >= 10
    p, _ = held[0]
    assert p.toucher == "right" and p.spring_tails == frozenset({"right"})
    N = [p.observe(u)["N_contact"] for p, u in held]
    assert min(N) >= -TOL * p.fh and N[1] > N[0] > 0      # zero again at the release
    # released, the arch is the spring tail's again
    i = max(i for i, (q, _) in enumerate(r._states) if isinstance(q, FullArchSpringTipOnArm))
    assert type(r._states[i + 1][0]) is FullArchSpringTail


def test_the_conservative_loop_retraces_itself(loop):
    """At rows of the way back, held and released, the P of a push to the same dy,
    to 100 tol: a hinge, a spring and a frictionless push store or pass on all
    the work."""
    r = loop
    dys = [row["dy"] for row in r.points.rows]
    top = int(np.argmax(dys))
    states, rows = r._states[top + 1:], r.points.rows[top + 1:]
    held = [row for (p, _), row in zip(states, rows) if isinstance(p, FullArchSpringTipOnArm)]
    free = [row for (p, _), row in zip(states, rows)
            if type(p) is FullArchSpringTail and row["dy"] > 0.07]
    assert held and free
    for row in (held[0], held[-1], free[0]):
        pushed = run(dict(LOOP, load=dict(LOOP["load"], path=[0.0, row["dy"]])))
        assert pushed.points.rows[-1]["P"] == pytest.approx(row["P"], abs=100 * TOL)


def test_every_held_row_balances_virtual_work(held):
    name, r, rows = held
    assert len(rows) >= 2, name
    for p, u in rows:
        assert _virtual_work_gap(p, u) <= 1e-6, name


def test_on_dense_shapes_the_tip_is_on_the_arm(held):
    name, r, rows = held
    assert type(rows[0][0]) is (FullArchTipOnArm if name == "clamped_friction"
                                else FullArchSpringTipOnArm)
    assert rows[0][0].seg["left"].free == ("theta" if name == "loop" else "kappa")
    for p, u in (rows[0], rows[len(rows) // 2], rows[-1]):
        obs = p.observe(u)
        arms = _dense_arms(p, u)
        (s_t, pts_t), (s_o, pts_o) = arms["right"], arms["left"]
        # the tip on the left arm, at the contact's arc length from the load point
        d, foot = _distance_to_polyline(pts_t[-1], s_o, pts_o, 0.0)
        assert d <= 1e-9 and foot == pytest.approx(u[9], abs=1e-6), name
        # elsewhere apart: the rod near the tip is at the contact by construction,
        # the arms join at the load point, and the pressed hinge's tip comes to the
        # spring's rod on the substrate (the second contact, below); beside the
        # hinge both rods lie along the substrate, 7e-4 apart 0.05 from it
        away = (s_t > 0.1) & (s_t < s_t[-1] - 0.05)
        keep = s_o < s_o[-1] - 0.05
        gaps = [_distance_to_polyline(q, s_o[keep], pts_o[keep], 0.0)[0]
                for q in pts_t[away][::20]]
        assert min(gaps) > (1e-4 if name == "pressed" else 1e-3), name
        # both arms leave the same load point (the equations solve for z only)
        assert np.allclose(pts_t[0], pts_o[0], atol=1e-9), name
        # the rod flat on the substrate at its contact, the tip in the air
        i = int(np.argmin(np.abs(s_t - obs["s_contact_right"])))
        assert abs(pts_t[i, 1]) <= 1e-9 and abs(pts_t[i + 1, 1] - pts_t[i - 1, 1]) <= 1e-6
        assert pts_t[-1, 1] > 1e-3
        if name == "clamped_friction":
            continue
        # the spring's force from the tip's own displacement
        k = p.supports["right"].k
        assert obs["fx_right"] == pytest.approx(-k * (pts_t[-1, 0] - p.x0), abs=1e-6 * k)


def test_released_at_the_touch_the_tip_would_cross_the_arm(held):
    """The run's onset rule decides hold or release from the models' tangents.
    Apart from it: the free arch (a spring tail's or a rolled end's), solved by
    Newton at the first held row's dy, has the tip on the other side of the arm
    from the rod behind it, on dense shapes."""
    name, r, rows = held
    i0 = next(i for i, (p, _) in enumerate(r._states) if isinstance(p, FullArchTipOnArm))
    free, v = r._states[i0 - 1]
    assert isinstance(free, FullArch) and not isinstance(free, FullArchTipOnArm)
    arms = _dense_arms(free, v)
    s_t, pts_t = arms["right"]
    behind = pts_t[np.searchsorted(s_t, s_t[-1] - 0.02)]
    side = np.sign(_signed_side(behind, *arms["left"], 0.0))
    x = v.copy()
    x[-1] = rows[0][0].observe(rows[0][1])["dy"]
    out = newton(free, x, np.eye(len(x))[-1], TOL)
    assert out is not None, name
    arms = _dense_arms(free, out[0])
    assert side * _signed_side(arms["right"][1][-1], *arms["left"], 0.0) < -1e-6, name


def test_a_tip_held_on_a_pressed_hinge_s_arm(pressed):
    r = pressed
    kinds = [e["kind"] for e in r.events if e["kind"] != "limit_point"]
    assert kinds == ["rolling_contact", "end_pressed", "self_contact", "self_contact"]
    p, u = _held(r)[0]
    assert p.pressed_ends == frozenset({"left"}) and p.seg["left"].free == "kappa"
    assert p.press_margin(u, "left") > 0       # the hinge still pressed
    # the run stops at the second contact, said: the hinge's tip on the spring's rod
    assert r.status == 2 and "held on the left arm" in r.message
    assert "another contact comes: the arch touches itself: s = -1 meets" in r.message
    # from the touch on, the spring's rod grazes the hinge's tip along the substrate
    for p, u in _held(r):
        arms = _dense_arms(p, u)
        assert _distance_to_polyline(arms["left"][1][-1], *arms["right"], 0.1)[0] < 1e-5


def test_on_a_clamp_s_arm_a_held_tip_is_released(clamped):
    """160 deg, clamped on the left: the spring's tip leaves the arm again at
    dy = 0.398 while the push goes on (its push N back at zero, and released the
    tip moves off the arm, clear of it at the waypoint). The friction end's stays
    held to the push's end and leaves the arm on the release, below the dy where
    it landed (friction's hysteresis); the arch comes back to dy = 0 and every
    row obeys friction."""
    from test_hard_cases import rows_breaking_friction
    name, r, rows = clamped
    assert r.status == 0, r.message
    kinds = [e["kind"] for e in r.events if e["kind"] in ("self_contact", "ends_separate")]
    N = [p.observe(u)["N_contact"] for p, u in rows]
    assert N[1] > N[0] > 0 and min(N) >= -TOL * rows[0][0].fh
    if name == "clamped_spring":
        assert kinds == ["self_contact", "ends_separate"]
        touch, apart = (next(e for e in r.events if e["kind"] == k) for k in kinds)
        assert r.points.rows[-1]["dy"] > apart["dy"] > touch["dy"] + 0.1
        arms = _dense_arms(*r._states[-1])
        assert _distance_to_polyline(arms["right"][1][-1], *arms["left"], 0.0)[0] > 1e-3
    else:
        assert kinds == ["self_contact", "ends_separate"]
        touch, apart = (next(e for e in r.events if e["kind"] == k) for k in kinds)
        assert touch["dy"] - apart["dy"] > 0.01
        dys = [p.observe(u)["dy"] for p, u in rows]
        assert max(dys) == pytest.approx(0.5, abs=1e-9)
        assert r.points.rows[-1]["dy"] == pytest.approx(0.0, abs=TOL)
        i = max(i for i, (p, _) in enumerate(r._states) if isinstance(p, FullArchTipOnArm))
        assert type(r._states[i + 1][0]) is FullArch          # released: the free arch
        assert rows_breaking_friction(r.points.rows, MU, TOL, rows[0][0].f) == []


def test_the_jacobian_is_the_chain_rule(held):
    name, r, rows = held
    for k, (p, u) in enumerate((rows[0], rows[-1])):
        assert _jacobian_gap(p, u) <= 1e-6, name
        assert _jacobian_gap(p, _off(p, u, 60 + k)) <= 1e-6, name


def test_touches_still_not_held_say_why():
    """A standing tip on a spring's rolled arm, and a rolled spring tip on a lifted
    arm: from the same sweep and the 'all' sweep (seed 1)."""
    r = run({"arch": {"phi_deg": 178.12184392288424}, "ends": HINGE_SPRING,
             "load": {"path": [0.0, 0.281802359053802], "indenter": "held"},
             "solver": {"tol": 1e-6}})
    assert r.status == 2 and ("The left tip meets the other arm while a spring pulls a "
                              "rolled tail (right)") in r.message
    r = run({"arch": {"phi_deg": 174.96449441252514},
             "ends": {"support": "spring", "k": 6.465169228622821},
             "load": {"path": [0.0, 0.33994478621697394, 0.10806803783636475],
                      "offset": -1.0306361004286513}, "solver": {"tol": 1e-6}})
    assert r.status == 2 and "The left tip meets the right arm, whose end is lifted" in r.message


def test_the_arm_s_own_end_rolls_under_the_held_tip():
    """173.6 deg off centre (e/R = 0.562, mu = 0.455, tol 1e-6; the off-centre
    sweep, seed 13): the right end rolls, and at dy = 0.1380 its tip is held on
    the left arm. At 0.1382 the left end's tangent comes down to the substrate:
    it rolls too, the tip still held on its loaded rod (the run used to stop
    there). At 0.1390 the left tail's tip meets the right rod, a second contact,
    and the run stops and says so. On every held row, before the roll and
    after it: virtual work, the right tip on the left arm on dense shapes, and
    after it the left rod flat on the substrate at its rolling contact, its tail
    clear of it, and the contact point between that contact and the load point;
    N grows; every row obeys friction. At the roll both geometries hold the same
    state, and switching back (the unroll) returns it."""
    from test_hard_cases import rows_breaking_friction
    mu = 0.45488541175944297
    r = run({"arch": {"phi_deg": 173.60786431168316}, "ends": {"support": "friction", "mu": mu},
             "load": {"path": [0.0, 0.3670529082580553], "offset": 0.5621945349222288,
                      "indenter": "held"}, "solver": {"tol": 1e-6}})
    kinds = [(e["kind"], e.get("end")) for e in r.events]
    assert kinds[-3:] == [("self_contact", "right"), ("rolling_contact", "left"),
                          ("self_contact", "right")]
    assert r.status == 2 and "held on the left arm, and there another contact comes" in r.message
    rows = _held(r)
    rolled = [p.other_rolled for p, _ in rows]
    assert rolled[0] is False and rolled[-1] is True and sum(rolled) >= 2
    N = [p.observe(u)["N_contact"] for p, u in rows]
    assert all(b > a for a, b in zip(N, N[1:])) and N[0] > 0
    for p, u in rows:
        assert _virtual_work_gap(p, u) <= 1e-6
        arms = _dense_arms(p, u)
        assert _distance_to_polyline(arms["right"][1][-1], *arms["left"], 0.0)[0] <= 1e-9
        if p.other_rolled:
            s, pts = arms["left"]
            s_c = p.observe(u)["s_contact_left"]
            assert 0 < u[9] < s_c
            i = int(np.argmin(np.abs(s - s_c)))
            assert abs(pts[i, 1]) <= 1e-9 and abs(pts[i + 1, 1] - pts[i - 1, 1]) <= 1e-6
            tail = s > s_c + 1e-9           # (rolled by 6e-4 at most before the stop)
            assert tail.any() and pts[tail, 1].min() > 0
    assert rows_breaking_friction(r.points.rows, mu, 1e-6, r._states[0][0].f) == []
    # at the roll both geometries hold the same state (theta_end = pi, s_c = the
    # arm's length), and the switch back is the unroll's
    p, u = next((p, u) for p, u in rows if not p.other_rolled
                and abs(u[3] - np.pi) <= 1e-9)
    q, v = p.switch_rolling(u, "left")
    assert q.other_rolled and q.unroll_margin(v, "left") == 0.0
    res, _ = q.residual_jacobian(v)
    assert np.max(np.abs(res / q.residual_scale)) <= 1e-6
    a, b = p.observe(u), q.observe(v)
    for key in ("P", "dy", "dx_left", "dx_right", "N_contact"):
        assert b[key] == pytest.approx(a[key], abs=1e-9), key
    back, w = q.switch_rolling(v, "left")
    assert not back.other_rolled and np.allclose(w, u, rtol=0, atol=1e-12)


def test_a_hold_stops_where_the_rod_behind_the_tip_comes_to_lie_along_the_arm():
    """160 deg, clamped on the left, a spring end (k = 5) on the right, centred
    under the held indenter: the spring's lifted tip lands on the left arm at
    dy = 0.132 and is held; at 0.148 the rod just behind the tip turns onto the
    arm (the hold's angle margin), a line contact the model does not follow, and
    the run stops and says so. On dense shapes: the toucher's tangent at its tip
    parallel to the arm's at the contact there, and not at the touch."""
    r = run({"arch": {"phi_deg": 160.0}, "ends": {"left": CLAMP, "right": HINGE_SPRING["right"]},
             "load": {"path": [0.0, 0.5], "indenter": "held"}, "solver": {"tol": TOL}})
    assert r.status == 2 and ("held on the left arm, and there the right rod behind its tip "
                              "comes to lie along the left arm") in r.message
    rows = _held(r)

    def cross(p, u):
        """The sine of the angle between the right rod at its tip and the left arm
        at the contact, from the angles of dense DOP853 shapes (the left one's
        interpolated at the contact's arc length, to ~1e-8)."""
        q = copy.copy(p)
        q.shots, q._cache = "integrate", {}
        seg = q._segments(u, 4001, 1e-12)
        t = _tangent("right", seg["right"][1][-1])
        a = _tangent("left", np.interp(u[9], seg["left"][0], seg["left"][1]))
        return abs(t[0] * a[1] - t[1] * a[0])

    assert cross(*rows[0]) > 0.04           # the tip lands at 2.6 deg
    assert cross(*rows[-1]) <= 1e-6
    assert abs(rows[-1][0].contact_margins(rows[-1][1])["angle"]) <= 100 * TOL
    for p, u in rows:
        assert _virtual_work_gap(p, u) <= 1e-6


def test_a_contact_s_own_sample_takes_the_clearance_s_limit():
    """The substrate clearances are ratios that stay finite at a contact or an end
    (z/(s - s_c)^2 -> phi/2 at a rolling contact, z/(length - s) -> sin theta at a
    standing end, z/(s_c - s)^3 -> f_y/6 where a lying rod leaves): a sample of
    the contact itself that is off it by round-off (an arm built as a sum of piece
    lengths) takes the limit, not round-off over round-off."""
    from elastica_bvp.elastica.arch import (lying_substrate_gap, rolled_substrate_gap,
                                            substrate_gap)
    s_c, phi = 0.9633649283969347, 2.9
    s = np.array([0.0, 0.5, s_c + 1.1e-16])
    z = np.array([0.07, 0.02, -1.6e-16])
    assert rolled_substrate_gap(s, z, s_c, phi)[-1] == 0.5 * phi
    assert substrate_gap(np.array([0.0, 0.5, s_c - 1e-16]), z, s_c, 0.3)[-1] == np.sin(0.3)
    assert lying_substrate_gap(np.array([0.0, 0.5, s_c - 1e-16]), z, s_c, 6.0)[-1] == 1.0
    # samples a grid step off are ratios still
    assert rolled_substrate_gap(s[:2], z[:2], s_c, phi)[1] == pytest.approx(0.02 / (0.5 - s_c) ** 2)


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_held_tip_on_a_rolled_arm_is_no_substrate_contact_at_its_own_roll(tol):
    """A 172.6 deg friction arch (mu = 0.54) pushed far off centre under a held
    indenter (e/R = -0.495; the off-centre tolerance sweep, seed 121): both ends
    roll, and the left tip lands on the right arm and is held there. At tol 1e-6
    the run stopped at dy = 0.5458, "the arch touches the substrate at s = 0.7989"
    (y = -1.6e-16): the right arm's own rolling contact, whose sample, a sum of
    piece lengths, lay round-off off s_c, made a clearance of -1.3e16. At tol 1e-9
    the run went on to its end. Now both do, with the same events, and every row's
    clearance is positive."""
    scene = {"arch": {"phi_deg": 172.60675676753283},
             "ends": {"support": "friction", "mu": 0.537086430971388},
             "load": {"path": [0.0, 0.5556922967886605], "offset": -0.4953316813998992,
                      "indenter": "held"}, "solver": {"tol": tol}}
    r = run(scene)
    assert r.status == 0, r.message
    assert [(e["kind"], e.get("end")) for e in r.events] == [
        ("rolling_contact", "left"), ("rolling_contact", "right"), ("self_contact", "left")]
    assert r.events[-1]["followed"]
    held = [(p, u) for p, u in r._states if isinstance(p, FullArchTipOnArm)]
    assert len(held) > 10
    assert all(p.contact_gaps(u)["substrate"] > 0 for p, u in held)


def test_beside_a_pressed_hinge_under_a_held_tip_the_clearance_is_the_rods_not_round_off():
    """A 166.0 deg arch, hinge left and friction end right (mu = 0.3), held
    indenter at e/R = 0.098 (the deep-hinged tolerance sweep, seed 274): the right
    end rolls, the left hinge is pressed, and the right tip lands on the left arm
    and is held. The held model's substrate clearance took the pressed hinge as a
    standing end, sin(theta_end), which is 0 there: the run stopped "beside the
    pressed hinge the rod comes down onto the substrate" wherever its round-off
    turned negative (dy = 0.1949, 0.2014, 0.1949, 0.1972 at tols 1e-6 to 1e-9).
    The clearance there is now the free arch's, kappa_end/2 (the rod rising as
    kappa s^2/2), and every tol stops at the same contact, the hinge's tip on
    the right arm's rod.

    Checked on dense DOP853 shapes: on every held row the left arm stands above
    the substrate but at its hinge, rising there as kappa_end s^2/2 with kappa_end
    > 0; at the stop the hinge's tip lies on the right arm's rod."""
    scene = {"arch": {"phi_deg": 165.97824579190683},
             "ends": {"left": {"support": "pinned"}, "right": {"support": "friction", "mu": MU}},
             "load": {"path": [0.0, 0.5713780240228848], "indenter": "held",
                      "offset": 0.0980449054359914}}
    stops = []
    for tol in (1e-6, 1e-9):
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 2, r.message
        assert "another contact comes: the arch touches itself: s = -1 meets" in r.message
        held = _held(r)
        assert len(held) >= 3
        for p, u in held:
            assert p.pressed_ends == frozenset({"left"})
            kappa = p.observe(u)["kappa_end_left"]
            assert kappa > 0 and p.contact_gaps(u)["substrate"] > 0
            s, pts = _dense_arms(p, u)["left"]
            length = p.seg["left"].length
            assert s[-1] == pytest.approx(length, abs=1e-12) and abs(pts[-1, 1]) <= 1e-9
            assert pts[:-1, 1].min() > 0
            near = (length - s > 1e-3) & (length - s < 1e-2)
            assert pts[near, 1] / (length - s[near]) ** 2 == pytest.approx(kappa / 2, rel=0.02)
        arms = _dense_arms(*held[-1])
        assert _distance_to_polyline(arms["left"][1][-1], *arms["right"], 0.1)[0] < 100 * tol
        stops.append(r.events[-1]["dy"])
    assert stops[0] == pytest.approx(stops[1], abs=100 * 1e-6)
