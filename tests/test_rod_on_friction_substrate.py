"""A friction end's arm held on the substrate between its end and the load point
(elastica/rod_on_substrate.py with a friction law at the contact), where the run
used to stop at the touch ("Its end is a friction end").

The substrate under a friction end is the end's own: its contact with the rod
obeys the end's mu. It sticks (the rod rolls on it without slipping: the slide
coordinate x_c - cos(theta_c) s_c stays put) while |T| <= mu N, and slips with
T = -+ mu N the way the slide goes. Three scenes:

* ROUGH: 100 deg, e/R = -0.47, free indenter, mu = 4, pushed to 0.56 and
  released to 0.50. The left arm's rod touches at dy = 0.541 and slips outward;
  its slide reverses at 0.557 and it sticks; released, it slips inward and
  leaves the substrate again.
* HINGED: 114 deg, hinge left and friction end right (mu = 0.3), e/R = -0.43,
  held indenter: the right arm's rod touches and slips outward, and later the
  end slips outward too.
* SNAP (the off-centre sweep's seed 3, scene 155): 107.5 deg, mu = 0.712,
  e/R = -0.471: after a first snap the right rod touches and slips, then the
  left end's unstable slip starts a snap whose search lets the rod go.

Checked against what the model does not solve for: virtual work with the
contact's friction work T d(slide) (the slide from dense DOP853 shapes), the
slide itself measured on those shapes, the friction law row by row, the
Jacobian against central differences, and the release back where the touch was.
"""

import copy

import numpy as np
import pytest

from elastica_bvp import run
from elastica_bvp.elastica.rod_on_substrate import FullArchRodOnSubstrate
from elastica_bvp.numerics.continuation import tangent
from test_hard_cases import honest
from test_held_jacobians import _jacobian_gap, _off

TOL = 1e-8
ROUGH = {"arch": {"phi_deg": 100.0}, "ends": {"support": "friction", "mu": 4.0},
         "load": {"path": [0.0, 0.56, 0.50], "offset": -0.47, "indenter": "free"},
         "solver": {"tol": TOL}}
HINGED = {"arch": {"phi_deg": 114.0}, "ends": {"left": {"support": "pinned"},
                                               "right": {"support": "friction", "mu": 0.3}},
          "load": {"path": [0.0, 0.62], "offset": -0.43}, "solver": {"tol": TOL}}
SNAP = {"arch": {"phi_deg": 107.51488610367106},
        "ends": {"support": "friction", "mu": 0.7118764295787056},
        "load": {"path": [0.0, 0.5598935369134176], "offset": -0.4713305752416946,
                 "indenter": "held"}, "solver": {"tol": 1e-6}}


@pytest.fixture(scope="module")
def rough():
    r = run(ROUGH)
    assert r.status == 0, r.message
    return r


@pytest.fixture(scope="module")
def hinged():
    r = run(HINGED)
    assert r.status == 0, r.message
    return r


def _held(r):
    return [(p, u, row) for (p, u), row in zip(r._states, r.points.rows)
            if isinstance(p, FullArchRodOnSubstrate)]


def _slide_dense(p, u, end):
    """x_c - cos(theta_c) s_c in the end's frame, x_c read off the arm shot densely by
    DOP853 (not the closed-form shots the run used) at the contact's arc length."""
    q = copy.copy(p)
    q.shots, q._cache = "integrate", {}
    s, _, x, _ = q._segments(u, 2001, 1e-12)[end]
    s_c = float(u[p._contact_index(end)])
    k = int(np.argmin(np.abs(s - s_c)))
    assert s[k] == pytest.approx(s_c, abs=1e-12)         # the contact is a sample
    sign = 1.0 if end == "right" else -1.0
    return sign * float(x[k]) - np.cos(p.touch_angles[end]) * s_c


def _work_gap(p, u, eps=1e-4):
    """|dE/dsigma - work rate| along the tangent, relative: the work of P, of the
    ends' horizontal reactions and of the contact's horizontal push T on the
    material point it holds, whose velocity is the slide's rate (dense shapes).
    A stuck contact does no work; a slipping one dissipates."""
    t = tangent(p, u, np.eye(len(u))[-1] / p.scale) * p.scale
    dE = (p.energy(u + eps * t) - p.energy(u - eps * t)) / (2 * eps)
    o = p.observe(u)
    work = o["P"] * (p.gradient(u, "dy") @ t)
    for end in ("right", "left"):
        work += o[f"fx_{end}"] * (p.gradient(u, f"dx_{end}") @ t)
    for end in p._contacts():
        d_slide = (_slide_dense(p, u + eps * t, end) - _slide_dense(p, u - eps * t, end)) / (2 * eps)
        work += o[f"T_substrate_{end}"] * d_slide
    return abs(dE - work) / (1 + abs(work))


def test_the_rough_contact_slips_sticks_and_slips_back_off(rough):
    r = rough
    kinds = [e["kind"] for e in r.events]
    assert kinds == ["substrate_contact", "substrate_stick", "substrate_slip",
                     "substrate_release"]
    touch, stick, slip, free = r.events
    assert touch["end"] == "left" and touch["followed"] and touch["contact_mode"] == "slip_out"
    assert stick["reason"] == "slip velocity reversed" and touch["dy"] < stick["dy"] < 0.56
    assert slip["direction"] == "slip_in" and slip["dy"] < stick["dy"]
    # both ends stay stuck: the free arch has one path, which touches the substrate at
    # one point, so the rod must leave it where it came (the push and the slide
    # between are the contact's friction hysteresis)
    assert set(r.points["state_left"]) == set(r.points["state_right"]) == {"stuck"}
    assert free["dy"] == pytest.approx(touch["dy"], abs=100 * TOL)
    assert free["P"] == pytest.approx(touch["P"], abs=100 * TOL * r._states[0][0].f)
    assert max(r.points["residual"]) <= TOL


@pytest.mark.parametrize("name", ["rough", "hinged"])
def test_every_held_row_obeys_the_contacts_friction_law(name, request):
    r = request.getfixturevalue(name)
    held = _held(r)
    assert len(held) >= 8
    modes = set()
    for p, u, row in held:
        for end in p._contacts():
            mode, mu = row[f"state_substrate_{end}"], p.supports[end].mu
            N, T = row[f"N_substrate_{end}"], row[f"T_substrate_{end}"]
            modes.add(mode)
            scale = 10 * TOL * p.f
            assert N >= -scale
            if mode == "stuck":
                assert abs(T) <= mu * N + scale
            else:
                assert T == pytest.approx(-mu * N if mode == "slip_out" else mu * N, abs=scale)
    assert modes == ({"slip_out", "stuck", "slip_in"} if name == "rough" else {"slip_out"})


@pytest.mark.parametrize("name", ["rough", "hinged"])
def test_the_slide_on_dense_shapes_stands_still_while_stuck_and_moves_the_way_it_slips(
        name, request):
    """The slide coordinate read off dense shapes: the model's own to 1e-9; constant
    along a stuck stretch (the rod rolls on the substrate without slipping), and
    moving outward (inward) from row to row where the contact slips out (in)."""
    r = request.getfixturevalue(name)
    held = _held(r)
    end = held[0][0]._contacts()[0]
    slides = []
    for p, u, row in held:
        x = _slide_dense(p, u, end)
        assert x == pytest.approx(p.observe(u)[f"slide_substrate_{end}"], abs=1e-9)
        slides.append((row[f"state_substrate_{end}"], x))
    for (m0, x0), (m1, x1) in zip(slides, slides[1:]):
        if m0 == m1 == "stuck":
            assert abs(x1 - x0) <= 1e-7
        elif m1 in ("slip_out", "slip_in") and m0 == m1:
            assert (x1 - x0) * (1 if m1 == "slip_out" else -1) > 1e-7


@pytest.mark.parametrize("name", ["rough", "hinged"])
def test_held_rows_balance_virtual_work_with_the_contacts_friction(name, request):
    """Leaving out the contact's work T d(slide), or its T from the loaded rod's
    force or from the free indenter's Q, breaks this balance."""
    held = _held(request.getfixturevalue(name))
    for p, u, _ in held[::max(1, len(held) // 6)]:
        assert _work_gap(p, u) <= 1e-6


@pytest.mark.parametrize("name", ["rough", "hinged"])
def test_the_jacobian_matches_central_differences(name, request):
    held = _held(request.getfixturevalue(name))
    seen = set()
    for p, u, row in held:
        mode = row[f"state_substrate_{p._contacts()[0]}"]
        if mode in seen:
            continue
        seen.add(mode)
        assert _jacobian_gap(p, u) <= 1e-6
        assert _jacobian_gap(p, _off(p, u, 3)) <= 1e-6


def test_sticking_at_the_touch_would_leave_the_cone_so_the_contact_slips(rough):
    """At the touch (N = T = 0) a stuck contact's cone is a point: the contact rules
    chose slipping outward. Held stuck there instead, the rod's push would grow
    with |dT| > mu dN (out of its cone at once); slipping, its slide moves outward
    along the loading, as it must."""
    p, u, row = _held(rough)[0]
    end = p._contacts()[0]
    mu = p.supports[end].mu
    slide = p.observe(u)[f"slide_substrate_{end}"]
    for mode, anchor in (("stuck", slide), ("slip_out", None)):
        q = p.with_contact_modes({end: mode}, {end: anchor} if anchor is not None else None)
        t = tangent(q, u, np.eye(len(u))[-1] / q.scale) * q.scale
        t = t if t[-1] > 0 else -t
        dN = q.gradient(u, f"N_substrate_{end}") @ t
        dT = q.gradient(u, f"T_substrate_{end}") @ t
        assert dN > 0
        if mode == "stuck":
            assert abs(dT) > mu * dN
        else:
            assert q.gradient(u, f"slide_substrate_{end}") @ t > 0


def test_a_snaps_search_lets_the_rod_go_and_lands():
    """SNAP: the right rod touches after the first snap, slipping outward; the left
    end's unstable slip at dy = 0.524 starts a snap whose search releases the rod
    (its push back at zero) and lands, P 28.2 -> 6.5. Every row within tol; the
    landing's stuck ends inside their cones."""
    r = run(SNAP)
    assert r.status == 0, r.message
    kinds = [e["kind"] for e in r.events]
    touch = r.events[kinds.index("substrate_contact")]
    assert touch["followed"] and touch["end"] == "right"
    snap = [e for e in r.events if e["kind"] == "snap"][-1]
    assert snap["dy_snap"] > touch["dy"] and snap["force_drop"] > 15
    released = [e for e in r.events if e["kind"] == "substrate_release"]
    assert released and all(e.get("during") == "snap" for e in released)
    assert max(r.points["residual"]) <= 1e-6
    land = [row for row in r.points.rows if row.get("landing")][-1]
    for end in ("left", "right"):
        if land[f"state_{end}"] == "stuck":
            assert abs(land[f"fx_{end}"]) <= 0.7118764295787056 * land[f"fy_{end}"] + 1e-6


# the variant draws' seed 226: force control, and the rod touches on a snap's
# search where the load point has come down to 2.9e-5 above the substrate
NEAR_LOAD = {"arch": {"phi_deg": 131.41340740701798},
             "ends": {"support": "friction", "mu": 0.18702382280312402},
             "load": {"path": [0.0, 52.83621398835217], "offset": 0.7160281496073841,
                      "control": "force"}}


def test_a_touch_on_a_snaps_search_whose_entered_laws_are_singular_obeys_friction():
    """The right rod touches 0.007 from the load point on a snap's search. Entered
    as it is (both feet slipping, the contact stuck), its path is singular: T
    trades against Q through the short, almost rigid stretch between them. At tol
    1e-9 the corrector then failed (-1) with the contact far out of its cone
    (|T| 238 times its push N). The laws are now chosen jointly there: at both tols the run
    reaches its last waypoint, every held row (stable and on the search) obeys
    the contact's law, and the snap lands at the same point."""
    mu = NEAR_LOAD["ends"]["mu"]
    landed = {}
    for tol in (1e-6, 1e-9):
        r = run({**NEAR_LOAD, "solver": {"tol": tol}})
        assert r.status == 0, r.message
        touch = [e for e in r.events if e["kind"] == "substrate_contact"]
        assert touch and touch[0]["followed"] and touch[0]["during"] == "snap"
        for rows in [r.points] + list(r.unstable):
            if "N_substrate_right" not in rows.columns:
                continue
            N = np.asarray(rows["N_substrate_right"], float)
            T = np.asarray(rows["T_substrate_right"], float)
            held = np.isfinite(N)
            assert np.all(N[held] >= -tol)
            assert np.all(np.abs(T[held]) <= mu * N[held] + 10 * tol * (1 + np.abs(T[held])))
        snap = [e for e in r.events if e["kind"] == "snap"][-1]
        landed[tol] = (snap["dy"], snap["P"])
    assert landed[1e-6] == pytest.approx(landed[1e-9], rel=1e-5)


def _null_vector(p, u):
    """The unit null vector of the scaled Jacobian (numpy's SVD, not the engine's
    bordered solve)."""
    _, J = p.residual_jacobian(u)
    return np.linalg.svd(J * p.scale / p.residual_scale[:, None])[2][-1]


def test_a_contact_stuck_on_the_substrate_holds_the_arch_sideways_when_both_ends_slip(rough):
    """With both ends slipping under the free indenter (Q = 0), nothing fixes the
    arch's abscissa: the mode set's one motion is a rigid sideways slide (only
    the load point's abscissa x_p moves, at fixed load), and the rules say it has
    no regular path (``_no_horizontal_hold``). A rod's contact stuck on the
    substrate fixes the abscissa: the path then moves the load, and the rules say
    nothing of a slide. Checked on ROUGH's held rows, the null vector of the
    Jacobian against the rules' own word."""
    from elastica_bvp.protocol import Driver
    for p, u, _ in _held(rough)[::10]:
        end = p._contacts()[0]
        slipping = p.with_modes({e: "slip_out" for e in p.ends})
        stuck = slipping.with_contact_modes(
            {end: "stuck"}, {end: p.observe(u)[f"slide_substrate_{end}"]})
        sliding = slipping.with_contact_modes({end: "slip_out"})
        t_slide, t_stuck = _null_vector(sliding, u), _null_vector(stuck, u)
        x_p = 6                 # FullArch: (q_R, fx_R, fy_R, q_L, fx_L, fy_L, x_p, ...)
        assert abs(t_slide[x_p]) == pytest.approx(1.0, abs=1e-8)
        assert "holds nothing horizontally" in Driver._no_horizontal_hold(sliding)
        assert abs(t_stuck[-1]) > 1e-3 and abs(t_stuck[x_p]) < 1 - 1e-3
        assert Driver._no_horizontal_hold(stuck) == ""


PINCHED = {"arch": {"phi_deg": 19.90308070572483},
           "ends": {"support": "friction", "mu": 0.9338292527848034},
           "load": {"path": [0.0, 23.672964826592192], "offset": 0.13004222197045506,
                    "control": "force"}}


def test_a_slide_that_comes_to_rest_under_a_growing_push_does_not_stick_on_round_off():
    """A 19.9 deg friction arch pushed off-centre under force control (a random
    sweep's scene; seed 246's 30.0 deg arch is of its kind). At P = 1.22 its right
    arm's rod touches the substrate 1.6e-3 from the load point and slips outward.
    Pushed on, the indenter pinches the rod onto the substrate: the stretch between
    contact and load point shrinks like 1/P, the load point's height like 1/P^2,
    and the slide comes to rest, its rate falling to 1e-14. That rate's sign was
    the solve's: the contact "stuck" where round-off turned it (P = 21.6, 23.6 and
    22.5 at tols 1e-6, 1e-8 and 1e-9), and stuck beside the held load point the
    set is singular, so the run stalled (-1) there. A slide rate within RATE_EPS
    of zero now has no sign (Event.floor), and the run reaches its waypoint.

    Checked on what the model does not solve for: the slide read off dense DOP853
    shapes never moves against the slip (beyond 10 tol) and over the last half of
    the push moves less than tol (at rest); numpy's SVD finds the stuck set
    singular to round-off there and the slipping one regular; and the two tols
    give the same last state."""
    last = {}
    for tol in (1e-6, 1e-9):
        r = honest(run({**PINCHED, "solver": {"tol": tol}}), tol)
        assert r.status == 0, r.message
        assert r.points["P"][-1] == pytest.approx(PINCHED["load"]["path"][-1], abs=tol)
        assert "substrate_stick" not in [e["kind"] for e in r.events]
        held = _held(r)
        assert len(held) >= 20 and {row["state_substrate_right"] for *_, row in held} == \
            {"slip_out"}
        slide = np.array([_slide_dense(p, u, "right") for p, u, _ in held])
        assert np.diff(slide).min() >= -10 * tol
        P = np.array([row["P"] for *_, row in held])
        rest = slide[P >= P[-1] / 2]
        assert abs(rest[-1] - rest[0]) <= tol
        p, u, row = held[-1]
        obs = p.observe(u)
        stuck = p.with_contact_modes({"right": "stuck"}, {"right": obs["slide_substrate_right"]})
        for q, singular in ((p, False), (stuck, True)):
            J = q.residual_jacobian(u)[1] * q.scale / np.asarray(q.residual_scale)[:, None]
            sv = np.linalg.svd(J, compute_uv=False)
            assert (sv[-1] / sv[0] < 1e-10) == singular, (q.contact_modes, sv[-1] / sv[0])
        last[tol] = obs
    for key in ("dy", "s_substrate_right", "N_substrate_right", "dx_left"):
        assert last[1e-6][key] == pytest.approx(last[1e-9][key], abs=100 * 1e-6)
