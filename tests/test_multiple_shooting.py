"""Multiple shooting on the full arch: each end's rod shot in pieces at large forces.

At large forces a shot's sensitivity to its start grows as exp(sqrt|f| length),
and single shooting's Newton basin shrinks with it. The full arch then cuts each
end's rod into pieces, with (theta, kappa) at each cut as unknowns and matching
conditions there (full_arch.py, ``with_pieces``). These tests hold it to the
one-shot model and to the integrator's variational equations.
"""
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from elastica_bvp import run
from elastica_bvp.elastica import full_arch, ode
from elastica_bvp.elastica.supports import Support

DEEP_PUSH = Path(__file__).parent.parent / "examples" / "deep_push_max_force.toml"


def deep_push(max_force):
    scene = tomllib.loads(DEEP_PUSH.read_text())
    scene["solver"]["max_force"] = max_force
    return scene


def _work_and_energy(r, dys):
    """At three equally spaced waypoints dys of run r: the work of P over them
    (Simpson's rule), the change of bending energy (Simpson on 4001 samples a
    piece), P there and the models."""
    E, P, models = [], [], []
    for w in dys:
        (i,) = [k for k, row in enumerate(r.points.rows) if abs(row["dy"] - w) < 1e-9]
        m, u = r._states[i]
        E.append(m.energy(u, 4001))
        P.append(r.points.rows[i]["P"])
        models.append(m)
    h = dys[1] - dys[0]
    return h / 3 * (P[0] + 4 * P[1] + P[2]), E[2] - E[0], P, models


@pytest.mark.parametrize("theta0, fx, fy, length", [
    (2.3, 30.0, -12.0, 0.6), (0.4, -5.0, 80.0, 0.3), (3.0, 150.0, 400.0, 0.05)])
def test_a_cut_s_angle_derivative_from_the_rotation_invariance(theta0, fx, fy, length):
    """A piece that starts at a cut has theta there as an unknown; its derivative
    comes from the elastica's rotation invariance (full_arch._end_shot). At
    kappa0 = phi that is the moment-free segment's theta column, which DOP853's
    variational equations give directly."""
    phi = 2.0
    rtol = 1e-13
    cut = ode.shoot(phi, [phi, fx, fy], rtol, length=length, free="kappa", theta_end=theta0,
                    method="integrate")
    y, d = cut.y0, cut.dy0
    by_rotation = np.array([1.0, 0.0, y[3], -y[2]]) - fy * d[:, 1] + fx * d[:, 2]
    direct = ode.shoot(phi, [theta0, fx, fy], rtol, length=length, free="theta",
                       method="integrate").dy0[:, 0]
    scale = 1.0 + np.max(np.abs(direct))
    assert np.max(np.abs(by_rotation - direct)) <= 1e-9 * scale


@pytest.fixture(scope="module")
def large_force_state():
    """The deep push's last state at P = 100 on single shooting (the switch to pieces
    disabled), whose near end lies on the substrate and whose far one is a hinge: a
    shot amplifies ~4e3-fold."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(full_arch, "PIECE_AMPLIFICATION", math.inf)
        r = run(deep_push(100.0))
    assert r.status == 4, r.message
    m, u = r._states[-1]
    assert m.pieces == 1 and m.observe(u)["amplification"] > 1e3
    return m, u


@pytest.mark.parametrize("n", [2, 3, 5])
def test_cutting_the_rod_into_pieces_keeps_the_state(large_force_state, n):
    """The same equilibrium in n pieces per end: the cuts' states are shot from the
    old pieces, so the residual stays at the one-shot model's, every observable,
    shape and energy are the same, and each piece amplifies less (roughly the n-th
    root). The Jacobian of the cut model agrees with central differences."""
    m, u = large_force_state
    tol = m.tol
    m2, u2 = m.with_pieces(u, n)
    assert m2.pieces == n and len(u2) == len(u) + 4 * (n - 1)
    G, _ = m.residual_jacobian(u)
    G2, J2 = m2.residual_jacobian(u2)
    assert np.max(np.abs(G2 / m2.residual_scale)) <= max(1e-9, 10 * np.max(np.abs(G / m.residual_scale)))
    assert m2.verified_residual(u2) <= tol
    o, o2 = m.observe(u), m2.observe(u2)
    for k in ("P", "dy", "Q", "fx_left", "fy_right", "dx_left", "dx_right"):
        assert o2[k] == pytest.approx(o[k], abs=1e-9 * (1 + abs(o[k])))
    assert o2["amplification"] < o["amplification"] ** (2.0 / n)
    assert m2.energy(u2) == pytest.approx(m.energy(u), rel=1e-8)
    for kind in ("substrate", "self"):
        assert m2.contact_gaps(u2)[kind] == pytest.approx(m.contact_gaps(u)[kind], abs=1e-6)
    x, y = m.shape(u, 201)
    x2, y2 = m2.shape(u2, 201)
    assert x2[0] == pytest.approx(x[0], abs=1e-9) and y2[-1] == pytest.approx(y[-1], abs=1e-9)
    # the Jacobian, column by column, against central differences in scaled variables
    Jfd = np.empty_like(J2)
    for c in range(len(u2)):
        h = 1e-6 * m2.scale[c]
        up, um = u2.copy(), u2.copy()
        up[c] += h
        um[c] -= h
        Jfd[:, c] = (m2.residual_jacobian(up)[0] - m2.residual_jacobian(um)[0]) / (2 * h)
    scaled = (Jfd - J2) * m2.scale / m2.residual_scale[:, None]
    assert np.max(np.abs(scaled)) <= 1e-4 * max(1.0, np.max(np.abs(J2 * m2.scale / m2.residual_scale[:, None])))
    # back to one piece: the same unknowns as before
    m1, u1 = m2.with_pieces(u2, 1)
    assert m1.pieces == 1 and np.allclose(u1, u, rtol=0, atol=1e-9 * np.max(np.abs(u)))


def test_undeformed_cuts_are_the_stress_free_arc():
    """The stress-free start in pieces: every cut on the arc theta = phi (1 - d), the
    residual zero, and the start equal to one piece's."""
    sup = Support("pinned")
    one = full_arch.FullArch(math.radians(130), {"left": sup, "right": sup},
                             "displacement", 1e-8, s_e=0.2)
    cut = full_arch.FullArch(math.radians(130), {"left": sup, "right": sup},
                             "displacement", 1e-8, s_e=0.2)
    cut.pieces = 3
    cut._rescale()
    u = cut.undeformed()
    G, _ = cut.residual_jacobian(u)
    assert np.max(np.abs(G)) <= 1e-13
    _, u_from_one = one.with_pieces(one.undeformed(), 3)
    assert np.allclose(u, u_from_one, atol=1e-13)


def test_multiple_shooting_follows_the_same_push_as_single_shooting(monkeypatch):
    """The deep push to P = 250: past an amplification of 1e3 the full arch
    doubles its pieces (twice here, at P ~ 70 and ~ 220), and it meets the cap at
    the same dy as single shooting (the switch disabled), to tol. Both locate the
    cap to tol in arclength; every point of both holds to tol on the re-check."""
    tol = 1e-6
    multi = run(deep_push(250.0))
    monkeypatch.setattr(full_arch, "PIECE_AMPLIFICATION", math.inf)
    single = run(deep_push(250.0))
    for r in (multi, single):
        assert r.status == 4, r.message
        assert max(r.points["residual"]) <= tol
    switches = [e for e in multi.events if e["kind"] == "method_switch"]
    assert [e["pieces"] for e in switches] == [2, 4]
    assert "multiple shooting" in multi.solver["methods_used"]
    assert not [e for e in single.events if e["kind"] == "method_switch"]
    assert multi.points["dy"][-1] == pytest.approx(single.points["dy"][-1], abs=10 * tol)
    # and along the way: P at the same dy, on rows of the single-shooting run
    dy_m, P_m = np.array(multi.points["dy"]), np.array(multi.points["P"])
    for row in single.points.rows[100::40]:
        assert np.interp(row["dy"], dy_m, P_m) == pytest.approx(row["P"], rel=1e-3)


def test_released_the_pieces_and_scales_come_back_and_the_path_is_reversible():
    """The deep push to dy = 0.58 (P ~ 290) and back to rest. Hinges, a frictionless
    indenter and substrate: the path is reversible. Up, the rod goes into 2 and then
    4 pieces; down, back to 2 and to one shot, with the natural force scales again
    for the small loads, where the lying rod and the pressed hinge are released. Each
    release comes at the dy and P of its onset (to 10 tol), in reverse order, and the
    arch is at rest at dy = 0."""
    tol = 1e-6
    scene = deep_push(None)
    del scene["solver"]["max_force"]
    scene["load"]["path"] = [0.0, 0.58, 0.0]
    r = run(scene)
    assert r.status == 0, r.message
    assert max(r.points["residual"]) <= tol
    switches = [(e["pieces"], e["to"]) for e in r.events if e["kind"] == "method_switch"]
    assert switches == [(2, "multiple shooting"), (4, "multiple shooting"),
                        (2, "multiple shooting"), (1, "shooting")]
    m, _ = r._states[-1]
    assert m.pieces == 1 and m.force_scale == 0.0
    on = [e for e in r.events if e["kind"] in ("end_pressed", "lying_contact")]
    off = [e for e in r.events if e["kind"] in ("lying_released", "end_released")]
    assert [e["kind"] for e in off] == ["lying_released", "end_released"]
    for a, b in zip(on, off[::-1]):
        assert b["end"] == a["end"]
        assert b["dy"] == pytest.approx(a["dy"], abs=10 * tol)
        assert b["P"] == pytest.approx(a["P"], abs=10 * tol * (1 + a["P"]))
    last = r.points.rows[-1]
    assert abs(last["dy"]) <= 10 * tol and abs(last["P"]) <= 10 * tol


def test_the_mirror_push_in_pieces_is_the_mirror_image():
    """The deep push at e and at -e, to P = 250 (four pieces per end from P ~ 220):
    the right end's cuts and the left end's sit in different places in u, and
    the pieces double where the larger amplification says. Mirrored, the same
    switches come at the same dy, the ends' events are exchanged, and P, Q and the
    ends' forces are the mirror images, to 100 tol."""
    tol = 1e-6
    a = run(deep_push(250.0))
    mirrored = deep_push(250.0)
    mirrored["load"]["offset"] = -mirrored["load"]["offset"]
    b = run(mirrored)
    flip = {"left": "right", "right": "left"}

    def events(r, swap):
        return [(e["kind"], round(e["dy"], 6), flip.get(e.get("end")) if swap else e.get("end"),
                 e.get("pieces")) for e in r.events]

    assert events(a, False) == events(b, True)
    assert len(a.points) == len(b.points)
    np.testing.assert_allclose(a.points["P"], b.points["P"], rtol=100 * tol, atol=100 * tol)
    np.testing.assert_allclose(a.points["Q"], -b.points["Q"], atol=100 * tol)
    for k in ("fx", "fy", "dx"):
        np.testing.assert_allclose(a.points[f"{k}_left"], b.points[f"{k}_right"],
                                   rtol=100 * tol, atol=100 * tol)


@pytest.mark.slow
def test_a_push_that_stalled_on_single_shooting_completes_in_pieces():
    """Found by the deep-hinge sweep (seed 4; its numbers rounded here): 132 deg,
    hinged, free indenter, e/R = 0.645, tol 1e-8. On single shooting it stalled at
    P ~ 374 (-1: the corrector did not converge at any step). In pieces it
    completes to P ~ 920, every point to tol, and the work of P over the last 2e-3
    of dy (Simpson, three waypoints) is the change of the pieces' bending energy to
    1e-7."""
    tol = 1e-8
    dys = (0.5734, 0.5744, 0.5754)
    r = run({"arch": {"phi_deg": 132.2276}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, *dys], "indenter": "free", "offset": 0.64534},
             "solver": {"tol": tol}})
    assert r.status == 0, r.message
    assert max(r.points["residual"]) <= tol
    assert [e["pieces"] for e in r.events if e["kind"] == "method_switch"] == [2, 4]
    work, dE, P, models = _work_and_energy(r, dys)
    assert P[-1] > 900 and all(m.pieces >= 4 for m in models)
    assert dE == pytest.approx(work, rel=1e-7)


@pytest.mark.slow
def test_the_uncapped_deep_push_reaches_its_force_maximum():
    """Uncapped, the deep push (to 0.95 of the point's height) crawled for most of
    an hour on single shooting. In pieces it reaches a maximum of P near
    dy = 0.6425 (P ~ 2400: the flattened hairpin at the load point gives way), and
    the snap from there finds no landing (-2): every point to tol."""
    scene = deep_push(None)
    del scene["solver"]["max_force"]
    r = run(scene)
    assert r.status == -2, r.message
    assert max(r.points["residual"]) <= 1e-6
    peak = [e for e in r.events if e["kind"] == "limit_point"]
    assert peak and peak[-1]["P"] >= max(r.points["P"]) - 1e-6 * peak[-1]["P"]
    assert max(e.get("pieces", 0) for e in r.events) >= 4


def test_virtual_work_in_pieces():
    """The deep push is conservative (hinges, a frictionless indenter and substrate):
    E(dy2) - E(dy0) = int P ddy. Near dy = 0.6 (P ~ 500, four pieces per end, the
    near end's rod lying down) the integral by Simpson's rule over waypoints 1e-3
    apart (its error ~ h^4 P^(4) / 90, ~1e-7 here) and the bending energy of the
    pieces' shapes agree to 1e-6 at tol 1e-6 (P/P ~ 1e-8). A wrong cut
    (a piece's start, a shape joined wrongly, a working scale that let Newton stop
    short) would show at first order."""
    scene = deep_push(None)
    del scene["solver"]["max_force"]
    dys = (0.598, 0.599, 0.600)
    scene["load"]["path"] = [0.0, *dys]
    r = run(scene)
    assert r.status == 0, r.message
    work, dE, P, models = _work_and_energy(r, dys)
    assert P[0] > 400 and all(m.pieces >= 4 and m.lying_ends for m in models)
    assert dE == pytest.approx(work, rel=1e-6)
