"""The held contacts' Jacobians (tip on a tail, tip on an arm) are the chain rule
through their shots (elastica/jets.py). Checked against a second method, central
differences of the residual itself, at held states of real runs and at points
off them (the chain rule holds everywhere, not only on solutions), in every
orientation and geometry the models have: either tip on the other's tail, a tip
on a standing arm, and a tip on a rolled arm.

Also two of the holds' rules that no run of the tests reaches, asked directly:
a hold stops at an end's lift-off, and a touch no held model takes says which
it is.

The tolerance: with closed-form shots (round-off ~1e-15) and steps 1e-6 of each
unknown's scale, the central difference is good to ~1e-9 of the scaled entries
(truncation h^2 ~ 1e-12, round-off 1e-15 / h ~ 1e-9); 1e-6 leaves room, and a
wrong chain-rule term is O(1) there.
"""
import tomllib
from pathlib import Path

import numpy as np
import pytest

from elastica_bvp import run
from elastica_bvp.elastica import jets
from elastica_bvp.elastica.arch import recast
from elastica_bvp.elastica.tip_on_arm import FullArchTipOnArm
from elastica_bvp.elastica.tip_on_tail import FullArchTipOnTail

ROOT = Path(__file__).resolve().parent.parent
TOL = 1e-8
STEP = 1e-6


def _jacobian_gap(p, u):
    """max |J - J_fd| over the scaled entries (columns by the unknowns' scales, rows
    by the residuals'), relative to 1 + the largest scaled entry."""
    _, J = p.residual_jacobian(u)
    Jf = np.empty_like(J)
    for i in range(len(u)):
        h = STEP * p.scale[i]
        up, dn = np.array(u, dtype=float), np.array(u, dtype=float)
        up[i] += h
        dn[i] -= h
        Jf[:, i] = (p.residual_jacobian(up)[0] - p.residual_jacobian(dn)[0]) / (2 * h)
    scaled = p.scale[None, :] / p.residual_scale[:, None]
    assert np.all(np.isfinite(J))
    return float(np.max(np.abs((J - Jf) * scaled)) / (1 + np.max(np.abs(Jf * scaled))))


def _off(p, u, seed):
    """A point near u, off the solution: each unknown moved by ~1e-3 of its scale."""
    return u + 1e-3 * p.scale * np.random.default_rng(seed).standard_normal(len(u))


@pytest.fixture(scope="module")
def tip_on_tail():
    """Fig. 2b(ii) on its symmetric branch: the touching tips' push returns to zero
    at dy = 0.215 and the right tip is held on the left tail to dy = 0.3."""
    r = run({"arch": {"phi_deg": 170}, "ends": {"support": "friction", "mu": 0.2},
             "load": {"path": [0.0, 0.3]}, "solver": {"tol": TOL, "follow": "symmetric"}})
    held = [(p, u) for p, u in r._states if type(p) is FullArchTipOnTail]
    assert len(held) >= 10
    return held


@pytest.fixture(scope="module")
def tip_on_arm():
    """The example examples/tip_lands_on_arm.toml (162.3 deg, hinged left): the right
    end rolls, and its tip is held on the standing left arm."""
    with open(ROOT / "examples" / "tip_lands_on_arm.toml", "rb") as f:
        scene = tomllib.load(f)
    held = [(p, u) for p, u in run(scene)._states if isinstance(p, FullArchTipOnArm)]
    assert len(held) >= 10 and not held[0][0].other_rolled
    return held


def test_a_tip_held_on_a_tail(tip_on_tail):
    for k, (p, u) in enumerate((tip_on_tail[1], tip_on_tail[len(tip_on_tail) // 2],
                                tip_on_tail[-1])):
        assert p.toucher == "right"
        assert _jacobian_gap(p, u) <= 1e-6
        assert _jacobian_gap(p, _off(p, u, k)) <= 1e-6


def test_the_left_tip_held_on_the_right_tail(tip_on_tail):
    """The other orientation: the left tip on the very tip of the right tail,
    from the run's state at the hand-over (released, N = 0), on either side."""
    p, u = tip_on_tail[0]
    full, w = p.released(u)
    for k, side in enumerate((1.0, -1.0)):
        mirror, v = FullArchTipOnTail.at_tips(full, w, "left", side)
        assert mirror.toucher == "left"
        assert _jacobian_gap(mirror, _off(mirror, v, 10 + k)) <= 1e-6


def test_a_tip_held_on_a_standing_arm(tip_on_arm):
    for k, (p, u) in enumerate((tip_on_arm[0], tip_on_arm[len(tip_on_arm) // 2],
                                tip_on_arm[-1])):
        assert _jacobian_gap(p, u) <= 1e-6
        assert _jacobian_gap(p, _off(p, u, 20 + k)) <= 1e-6


def test_a_tip_held_on_a_rolled_arm(tip_on_tail):
    """A rolled tip on the other arm's loaded rod with that end rolled too (the
    arm's outer piece then starts at its rolling contact, and its length is the
    difference of two unknowns). No run of the tests reaches it; the Jacobian's
    chain rule does not need a solution, so it is checked at the tip-on-tail
    state's arch with the contact put on the left arm's loaded rod."""
    p, u = tip_on_tail[len(tip_on_tail) // 2]
    arm = recast(p, FullArchTipOnArm, toucher="right", other_rolled=True)
    sigma = 0.5 * float(u[3])               # halfway along the left loaded rod
    v = np.concatenate([u[:9], [sigma], u[11:12]])
    assert arm.rolling_ends == frozenset({"right", "left"})
    for k in range(3):
        assert _jacobian_gap(arm, _off(arm, v, 30 + k)) <= 1e-6


def test_jets_follow_the_chain_rule():
    """The jets' arithmetic against the derivative of a closed expression:
    f(a, b) = a b - 2 cos(a) + sin(b) a + 3 - b."""
    a, b = jets.variables([0.7, -1.3])
    f = a * b - 2.0 * jets.cos(a) + jets.sin(b) * a + 3.0 - b
    va, vb = 0.7, -1.3
    assert float(f) == pytest.approx(va * vb - 2 * np.cos(va) + np.sin(vb) * va + 3 - vb,
                                     rel=1e-15)
    assert f.g == pytest.approx([vb + 2 * np.sin(va) + np.sin(vb),
                                 va + np.cos(vb) * va - 1.0], rel=1e-15)
    # numpy's numbers defer to the jet
    g = np.float64(2.0) * a - np.float64(1.0)
    assert isinstance(g, jets.Jet) and g.g == pytest.approx([2.0, 0.0])


def test_a_hold_stops_where_an_end_s_contact_force_returns_to_zero(tip_on_tail):
    """The held models keep both feet down (no one-foot geometry), so an end's
    lift-off on a hold stops the run, saying so, instead of the one-foot switch,
    which would recast the held model as a free full arch. No run of the tests
    reaches it: the driver is asked directly, at a held state."""
    from elastica_bvp.protocol import Driver
    p, u = tip_on_tail[len(tip_on_tail) // 2]
    dy = p.observe(u)["dy"]
    drv = Driver(p, [dy, dy + 0.01], TOL)
    got = drv._contact_transition("lift_off", "left", p, u, 1.0)
    assert got is not None and got[0] is p and got[2] is None and got[3]
    assert drv.status == 2
    assert "The right tip is held on the left end's tail" in drv.message
    assert "the left end's contact force returns to zero" in drv.message
    stop = drv.events[-1]
    assert stop["kind"] == "self_contact" and not stop["followed"]


def test_a_touch_that_no_model_holds_says_which_it_is(tip_on_arm):
    """The sentence for a touch of the full arch's arms that neither held model
    takes (TipContactRules._touch_not_held), at the example's last free state (the
    right end rolled, the left one a hinge standing): by where the two points
    are, from the centre."""
    from elastica_bvp.tip_contact_rules import TipContactRules
    from elastica_bvp.elastica.full_arch import FullArch
    with open(ROOT / "examples" / "tip_lands_on_arm.toml", "rb") as f:
        scene = tomllib.load(f)
    r = run(scene)
    i = next(i for i, (p, _) in enumerate(r._states) if isinstance(p, FullArchTipOnArm))
    full, u = r._states[i - 1]
    assert type(full) is FullArch and full.rolling_ends == frozenset({"right"})
    say = TipContactRules._touch_not_held
    s_e = full.s_e
    assert say(full, u, {"s": (-0.5, 0.5)}).startswith("Two points away from the tips meet")
    assert say(full, u, {"s": (-1.0, 1.0)}).startswith("The two tips meet")
    s_c = float(u[0])                   # the right end's contact, from the load point
    on_rod, on_tail = s_e + 0.3 * s_c, s_e + 0.5 * (s_c + full.seg["right"].length)
    assert say(full, u, {"s": (-1.0, on_rod)}) == (
        "The left tip, standing on the substrate, meets the right arm; the model holds only "
        "a rolled tip.")
    assert say(full, u, {"s": (-1.0, on_tail)}) == (
        "The left tip, standing on the substrate, meets the right end's rolled tail; the "
        "model holds only a rolled tip.")
    assert "whose end is in another geometry" in say(full, u, {"s": (-0.5, 1.0)})
