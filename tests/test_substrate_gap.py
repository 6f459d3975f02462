"""The substrate's clearance between a rod's samples (elastica/arch.py ``with_dips``).

The clearance is sampled along each arm, 1/120 apart; a rod that comes down
onto the substrate between two samples dips below them by up to kappa h^2 / 8.
Each interval's lowest point, on the cubic through its two samples' heights and
slopes, is checked too. Here against analytic curves (exact minima, and the
cubic's error bound), and on two scenes where the samples missed a touch,
against dense DOP853 shapes.
"""
import math

import numpy as np
import pytest

from elastica_bvp import rod_contact_rules, run
from elastica_bvp.elastica.arch import with_dips

H = 1.0 / 120


def _rod(z_of, dz_of, n=13):
    """Samples (s, theta, x, z) of a rod whose height is z_of(s), 1/120 apart:
    theta from dz/ds = -sin(theta)."""
    s = np.arange(n) * H
    return s, -np.arcsin(dz_of(s)), s.copy(), z_of(s)


@pytest.mark.parametrize("frac", np.linspace(0.0, 2.0, 41))
def test_a_parabola_dipping_between_samples_has_its_lowest_point_found_wherever_it_lies(frac):
    """z = z_min + kappa (s - s0)^2 / 2, 1e-6 below the substrate at s0, which
    moves across two intervals. The cubic through two samples' heights and
    slopes is the parabola itself, so the lowest point is z_min to round-off
    wherever s0 lies, a sample or between two; the samples alone stand up to
    kappa h^2 / 8 = 4.3e-5 above it."""
    kappa, z_min, s0 = 5.0, -1e-6, 5 * H + frac * H
    s, th, x, z = _rod(lambda s: z_min + 0.5 * kappa * (s - s0) ** 2,
                       lambda s: kappa * (s - s0))
    s2, th2, x2, z2 = with_dips(s, th, x, z)
    assert z2.min() == pytest.approx(z_min, abs=1e-15)
    assert s2[np.argmin(z2)] == pytest.approx(s0, abs=1e-9)
    assert np.all(np.diff(s2) > 0) and set(s).issubset(set(s2))
    if 0.1 < frac % 1.0 < 0.9:
        assert z.min() > 0.0              # the samples alone see no touch


@pytest.mark.parametrize("s0", [5.3 * H, 5.5 * H, 6.05 * H])
def test_a_smooth_dip_is_found_to_the_cubics_error_bound(s0):
    """z = z_min + A (1 - cos(k (s - s0))): the cubic Hermite's error is at most
    h^4 max|z''''| / 384 = h^4 A k^4 / 384, and so is the lowest point's."""
    A, k, z_min = 0.02, 12.0, -3e-7
    s, th, x, z = _rod(lambda s: z_min + A * (1 - np.cos(k * (s - s0))),
                       lambda s: A * k * np.sin(k * (s - s0)))
    z2 = with_dips(s, th, x, z)[3]
    assert z2.min() == pytest.approx(z_min, abs=H ** 4 * A * k ** 4 / 384)


def test_a_rod_rising_or_touching_at_a_sample_gets_no_dips():
    """A rod rising from the substrate (monotone) has no lowest point inside an
    interval; one tangent to it at a sample (a contact's own, z = 0 there) has
    its lowest point at that sample, and gets none beside it, where the
    clearance's ratio is singular."""
    for z_of, dz_of in ((lambda s: 0.1 + 0.3 * s, lambda s: 0.3 + 0 * s),
                        (lambda s: 2.0 * (s - 4 * H) ** 2, lambda s: 4.0 * (s - 4 * H))):
        s, th, x, z = _rod(z_of, dz_of)
        out = with_dips(s, th, x, z)
        assert len(out[0]) == len(s)


FRICTIONLESS_PINCH = {"arch": {"phi_deg": 94.56292068004853}, "ends": {"support": "frictionless"},
                      "load": {"path": [0.0, 51.54363495756128], "offset": 0.5661062202172648,
                               "control": "force"}}


def _dense(p, u, n=4001):
    """Each arm's (s from the load point, z) on a dense DOP853 shape."""
    return {end: (s, z) for end, (s, th, x, z) in p._segments(u, n, 1e-12).items()}


def _lowest_near(p, u, arm, s_at, width=0.02):
    """The arm's lowest point within ``width`` of s_at (from the load point): (z, s)."""
    s, z = _dense(p, u)[arm]
    near = np.abs(s - s_at) <= width
    k = int(np.argmin(np.where(near, z, np.inf)))
    return float(z[k]), float(s[k])


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_a_rod_that_touches_between_the_load_point_and_its_first_sample_is_held(tol):
    """A 94.6 deg arch on frictionless ends, pushed off-centre (e/R = 0.566) under
    force control (variant sweep, seed 43). Its right arm comes down onto the
    substrate 1.5e-3 from the load point, between the load point and the arm's
    first sample. The samples missed the touch: the run stopped where the load
    point itself reached the substrate, "the indented point reaches the
    substrate", with the rod beside it 3e-7 below (at tol 1e-6). Now the rod's
    touch is met first, held, and the push reaches its waypoint at both tols.

    Checked on dense DOP853 shapes (4001 samples): no recorded state has any
    point of the arch below the substrate by more than 100 tol, and at the touch
    the rod's lowest point is on it (100 tol) where the event says."""
    r = run({**FRICTIONLESS_PINCH, "solver": {"tol": tol}})
    assert r.status == 0, r.message
    touch = r.events[0]
    assert (touch["kind"], touch["end"], touch["followed"]) == ("substrate_contact", "right", True)
    s_e = r._states[0][0].s_e
    assert 0.0 < touch["where"]["s"] - s_e < H
    for i, (p, u) in enumerate(r._states):
        assert min(z.min() for _, z in _dense(p, u).values()) >= -100 * tol, i
    dy = np.asarray(r.points["dy"])
    i = int(np.argmin(np.abs(dy - touch["dy"])))          # the row at the touch
    assert abs(dy[i] - touch["dy"]) <= 100 * tol
    z, s = _lowest_near(*r._states[i], "right", touch["where"]["s"] - s_e)
    assert abs(z) <= 100 * tol
    assert s == pytest.approx(touch["where"]["s"] - s_e, abs=1e-3)


def test_a_snap_whose_arm_comes_down_between_samples_meets_the_substrate_first(monkeypatch):
    """A 135.2 deg hinged arch under a free indenter and force control, pushed to
    P = 69.4 and released (releases tolerance sweep, seed 314). Its snap's search
    from the fold at P = 59.6 stopped where the left arm's middle met the right
    tip lying on the substrate ("the arch touches itself"). The arm had dipped
    2.7e-6 into the substrate 1e-3 beside it, between two samples, unseen; at
    tol 1e-6 the stop also said the substrate (its nearest sample 9e-7 above),
    at 1e-9 not. Now the arm's touch of the substrate is met first, held, and
    the search lands; the run goes on, and both tols take the same route.

    Checked: tol 1e-6 against 1e-9, the same events, each at its dy to 100 tol of
    1e-6; and on dense DOP853 shapes at the touch (on the search, where no row
    keeps a state) the arm's lowest point is on the substrate (100 tol) where
    the event says, and nothing of the arch is below it."""
    held = []
    hold = rod_contact_rules.RodContactRules._hold_rod

    def spy(self, prob, u, d, during_snap=False):
        held.append((prob, u, during_snap))
        return hold(self, prob, u, d, during_snap)

    monkeypatch.setattr(rod_contact_rules.RodContactRules, "_hold_rod", spy)
    scene = {"arch": {"phi_deg": 135.16085067083753}, "ends": {"support": "pinned"},
             "load": {"indenter": "free", "control": "force",
                      "path": [0.0, 69.41865231977016, 6.820106440417418]}}
    events = {}
    for tol in (1e-6, 1e-9):
        held.clear()
        r = run({**scene, "solver": {"tol": tol}})
        assert r.status == 2 and "The indented point reaches the substrate" in r.message
        touch = next(e for e in r.events if e["kind"] == "substrate_contact")
        assert touch.get("during") == "snap" and touch["followed"] and touch["end"] == "left"
        p, u, during = next(h for h in held if h[2])
        assert min(z.min() for _, z in _dense(p, u).values()) >= -100 * tol
        z, s = _lowest_near(p, u, "left", p.s_e - touch["where"]["s"])
        assert abs(z) <= 100 * tol
        assert p.s_e - s == pytest.approx(touch["where"]["s"], abs=1e-3)
        events[tol] = r.events
    assert [(e["kind"], e.get("end")) for e in events[1e-6]] == \
        [(e["kind"], e.get("end")) for e in events[1e-9]]
    for a, b in zip(events[1e-6], events[1e-9]):
        assert a["dy"] == pytest.approx(b["dy"], abs=100 * 1e-6)
    assert not [e for e in events[1e-9] if e["kind"] == "self_contact"]
    assert math.isfinite(events[1e-9][-1]["P"])
