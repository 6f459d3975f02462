"""The full arch's self gap (elastica/self_gap.py) against exact geometry.

Arms here are analytic curves (lines and circular arcs) sampled the way the
models sample theirs, so every distance has a closed form: the gap must equal
it to the Hermite curves' accuracy, and change sign exactly where the curves
cross.
"""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from elastica_bvp.elastica.self_gap import Arm, arm_gap

N = 121


def line(p0, p1, s0=0.5, n=N):
    """A straight arm from p0 to its tip p1, arc lengths from s0."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    ln = np.linalg.norm(p1 - p0)
    s = np.linspace(0.0, ln, n)
    t = (p1 - p0) / ln
    pts = p0 + s[:, None] * t
    return Arm(s0 + s, pts[:, 0], pts[:, 1], np.full(n, t[0]), np.full(n, t[1]))


def arc(c, R, a0, a1, s0=0.5, n=N):
    """An arm along the circle (centre c, radius R) from angle a0 to its tip at a1."""
    a = np.linspace(a0, a1, n)
    sgn = np.sign(a1 - a0)
    x, z = c[0] + R * np.cos(a), c[1] + R * np.sin(a)
    return Arm(s0 + R * np.abs(a - a0), x, z, -sgn * np.sin(a), sgn * np.cos(a))


def test_parallel_lines_are_their_distance_apart():
    g, w = arm_gap(line([0, 0], [1, 0]), line([0, 0.3], [1, 0.3]))
    assert g == pytest.approx(0.3, abs=1e-12)


def test_a_tip_passing_over_another_tip_does_not_touch_it():
    """The left tip lies 0.0025 above the right one: the old test (equal
    abscissae) called this a contact. The gap is the tips' distance."""
    left = line([-1, 0.1], [0.05, 0.0025])
    right = line([1, 0.05], [0.05, 0.0])
    g, w = arm_gap(left, right)
    # The closest pair is the left tip and the right line: the left tip's foot
    # on it is inside the segment, while the right tip's foot on the left line
    # falls beyond the left tip.
    d = np.array([-0.95, -0.05]) / math.hypot(0.95, 0.05)
    exact = abs(d[0] * 0.0025)            # |d x (left tip - right tip)|
    assert g == pytest.approx(exact, rel=1e-9) and 0 < g < 0.0025
    assert w["s_left"] == pytest.approx(0.5 + math.hypot(1.05, 0.0975), abs=1e-12)


SPACINGS = 2.0 / (N - 1) + 2.4 / (N - 1)     # about the line's and the arc's sample spacing


@settings(max_examples=80, deadline=None)
@given(r=st.one_of(st.floats(0.2, 1.8), st.floats(1 - SPACINGS, 1 + SPACINGS)),
       ang=st.floats(-0.6, 0.6))
def test_tip_against_an_arc_is_its_radial_distance(r, ang):
    """A tip on a radius of the unit circle, r from its centre: the gap is |r - 1|,
    positive outside, and negative (crossed) inside, where the tip's arm comes
    from outside the circle. Within two sample spacings it is exact (Hermite
    curves, Newton); farther, the sampled distance, above it by at most a spacing."""
    c = np.array([0.0, 0.0])
    arm_b = arc(c, 1.0, -1.2, 1.2)
    tip = r * np.array([math.cos(ang), math.sin(ang)])
    start = 2.5 * np.array([math.cos(ang), math.sin(ang)])
    g, w = arm_gap(line(start, tip), arm_b)
    if abs(r - 1.0) < 1e-9:
        return
    arc_h = 2.4 / (N - 1)
    both = (2.5 - r) / (N - 1) + arc_h          # the two spacings
    # the sampled distance is within half an arc spacing above the exact one
    exact = r - 1.0 <= both - arc_h / 2
    if r > 1 and not exact:
        assert r - 1.0 - 1e-12 <= g <= r - 1.0 + arc_h / 2
    elif r > 1:
        assert g == pytest.approx(r - 1.0, abs=1e-9)
        assert w["s_left"] == pytest.approx(0.5 + 2.5 - r, abs=1e-9)
        assert w["s_right"] == pytest.approx(0.5 + ang + 1.2, abs=1e-6)
    else:
        assert g < 0
        # Shallow, with a line vertex past the arc, the depth is the tip's, sampled.
        # (Deeper, the rest of the arc beyond the crossing can be nearer the
        # line than the tip is to the arc; only the sign locates the contact.)
        if 0.7 < r < 1 - 2.0 / (N - 1):
            assert -g == pytest.approx(1.0 - r, abs=2.0 / (N - 1))


@settings(max_examples=40, deadline=None)
@given(d=st.floats(-0.05, 0.05), R=st.floats(0.3, 2.0))
def test_two_arcs_facing_each_other_touch_where_they_should(d, R):
    """Two circles of radius R bulging toward each other, their centres
    2 R + d apart: the interior-interior gap is d, and negative once they overlap."""
    a = arc(np.array([-R - d / 2, 0.0]), R, -1.0, 1.0)
    b = arc(np.array([R + d / 2, 0.0]), R, math.pi + 1.0, math.pi - 1.0)
    g, w = arm_gap(a, b)
    if abs(d) < 1e-4:
        return
    if d > 0:
        assert g == pytest.approx(d, abs=1e-9)
        assert w["x"] == pytest.approx(0.0, abs=1e-9) and w["y"] == pytest.approx(0, abs=1e-6)
    else:
        assert g < 0


def test_the_sign_flips_where_the_curves_cross_not_where_the_chords_do():
    """A tip moving through an arc sampled coarsely: the sign changes within
    1e-6 of the exact crossing, although a chord lies 4.5e-4 inside the arc."""
    c = np.array([0.0, 0.0])
    b = arc(c, 1.0, -1.2, 1.2, n=41)       # coarse: sagitta 4.5e-4, Hermite error ~3e-8
    ang = 0.03                              # between two samples
    u = np.array([math.cos(ang), math.sin(ang)])
    for r, sign in ((1.0 + 1e-6, 1), (1.0 - 1e-6, -1)):
        g, _ = arm_gap(line(2.5 * u, r * u), b)
        assert np.sign(g) == sign


@pytest.mark.parametrize("radius, delta, crossed", [
    (0.5, 5e-4, False),     # inside the circle, curving more: the chords cross it, the arc not
    (0.5, -5e-4, True),     # its top out through the circle
    (2.0, 5e-4, True),      # flatter: it leaves the circle at x = +-2 sqrt(delta), at 1.3 deg
])
def test_chords_that_cross_where_the_curves_do_not_are_no_contact(radius, delta, crossed):
    """A coarsely sampled arc (the unit circle, 10 deg between samples: its chords'
    sagitta is 3.8e-3) and a finely sampled arc of another radius whose top lies
    delta below the circle's: the arms meet at a grazing angle. Curving more
    (radius 0.5) and inside, it stays clear of the circle while the coarse chord
    over the top cuts it twice: the gap is the curves' distance, delta at the
    top, not a penetration. Its top outside (delta < 0), or flatter (radius 2,
    so that it leaves the circle 0.045 off the top), the curves cross and the gap
    is negative."""
    a = arc([0.0, 0.0], 1.0, math.radians(30), math.radians(150), n=13)
    b = arc([0.0, 1.0 - delta - radius], radius, math.radians(60), math.radians(120), s0=1.0)
    g, w = arm_gap(a, b)
    if crossed:
        assert g < 0
    else:
        assert g == pytest.approx(delta, rel=1e-6)
        assert w["x"] == pytest.approx(0.0, abs=1e-6)


def _scissors(crossed):
    """Two arms of one circle (radius 0.5), the right one turned by 0.01 rad about
    a point C of the left and running back along it, its tip 1e-4 short of C: two
    tips passing each other, as on the substrate when both tails come down.
    Crossed, the right tip lies 1e-6 inside the left arm, between two of its
    samples, where the left chord is 3.5e-5 further in. Apart, the right arm is
    moved out by 2e-6, its tip 1e-6 outside. Between C and the left tip the
    right arm bulges 5e-3 outward (a sin^2 bump), and it passes the left tip
    8e-4 off, on a right sample: that is the nearest sampled pair, 4e-3 nearer
    than the right tip is to any left sample, and a minimum of its own."""
    R, d, delta, bump, lo, hi = 0.5, 1e-4, 1e-6, 5e-3, 0.02, 0.08
    beta = -delta / d
    centre = np.array([0.0, R])

    def point(s):
        a = -math.pi / 2 + s / R
        return centre + R * np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])

    s_c = 108.5 / 120 + d              # the right tip midway between two left samples
    C, _ = point(s_c)
    rot = np.array([[math.cos(beta), -math.sin(beta)], [math.sin(beta), math.cos(beta)]])
    shift = np.zeros(2) if crossed else 2 * delta * (C - centre) / R
    o = C + rot @ (centre - C)          # the turned circle's centre

    def right_point(sig):      # sig: arc from C along the left arm
        p, t = point(s_c + sig)
        q, tq = C + rot @ (p - C), rot @ t
        n = (q - o) / R                                  # outward
        b, db = 0.0, 0.0
        if lo < sig < hi:
            w = math.pi * (sig - lo) / (hi - lo)
            b, db = bump * math.sin(w) ** 2, bump * math.sin(2 * w) * math.pi / (hi - lo)
        dq = tq + db * n + b * tq / R
        return q + b * n + shift, -dq / np.linalg.norm(dq)

    s = np.linspace(0.0, 1.0, 121)
    left = Arm(0.5 + s, *np.array([point(v)[0] for v in s]).T, *np.array([point(v)[1] for v in s]).T)
    sig0 = 0.3
    sig = np.unique(np.concatenate([np.linspace(-d, sig0, 37), [1.0 - s_c]]))[::-1]
    pts = [right_point(v) for v in sig]
    right = Arm(0.5 + sig0 - sig, *np.array([p for p, _ in pts]).T, *np.array([t for _, t in pts]).T)
    return left, right, right_point, centre, R, s_c, sig0


@pytest.mark.parametrize("crossed", [True, False])
def test_the_closest_pair_is_found_where_it_is_not_the_nearest_samples(crossed):
    """Newton started only from the nearest sampled pair (the left tip's) found
    that tip's own minimum, 8e-4 apart, and missed the right tip: a 168.8 deg
    friction arch's right tip went 3e-7 through the left arm, unseen for 4.4e-5
    in dy. Crossed, the gap is negative at C; apart, it is the right tip's
    distance from the circle, |q - centre| - R, exact (its foot is on the arm)."""
    left, right, right_point, centre, R, s_c, sig0 = _scissors(crossed)
    g, w = arm_gap(left, right)
    if crossed:
        assert g < 0
        assert w["s_left"] == pytest.approx(0.5 + s_c, abs=1e-7)
        assert w["s_right"] == pytest.approx(0.5 + sig0, abs=1e-7)
    else:
        sig = np.linspace(-1e-4, 0.05, 200001)
        exact = min(np.linalg.norm(right_point(v)[0] - centre) - R for v in sig[:2001])
        assert exact == pytest.approx(1e-6, rel=1e-3)      # the construction's own check
        # the Hermite curves' error, h^4 / (384 R^3) per arm: 1e-10 on the left
        assert g == pytest.approx(exact, abs=1e-9)


@pytest.mark.parametrize("x_c", [-0.30, -0.3312, -0.3320, -0.36])
def test_a_point_contact_on_the_substrate_inside_a_lying_stretch_has_gone_in(x_c):
    """A left arm lying on the substrate from x = -0.66 to its tip at -0.3312, and
    a right arm down on it at one point x_c (a held contact), rising as
    (x - x_c)^2 on both sides. Both lie on y = 0, so their distance as curves has
    no depth to turn negative by once x_c passes the tip, and short of it the
    right arm passes above the tip by only (x_c - tip)^2. Their distance along
    the substrate is the measure: minus how far the contact has gone in
    (x_c - tip < 0), the room left while it is short of the tip (> 0)."""
    from elastica_bvp.elastica.self_gap import flat_gap

    tip = -0.3312
    xl = np.concatenate([np.linspace(-0.2, -0.66, 40), np.linspace(-0.66, tip, 60)[1:]])
    zl = np.concatenate([np.linspace(0.05, 0.0, 40) ** 2, np.zeros(59)])
    zl[39:] = 0.0
    xr = np.linspace(-0.1, x_c - 0.2, 301)
    xr = np.sort(np.append(xr, x_c))[::-1]
    zr = (xr - x_c) ** 2
    zr[0] = 0.05                                   # the load point, off the substrate
    sl, sr = np.arange(len(xl)) * 0.01, np.arange(len(xr)) * 0.01
    got = flat_gap((sl, None, xl, zl), (sr, None, xr, zr), 0.0)
    assert got[0] == pytest.approx(x_c - tip, abs=1e-12)
    assert got[1]["y"] == 0.0
