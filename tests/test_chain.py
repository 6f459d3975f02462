"""The paper's discrete chain (issue 6) against the exact elastica.

References are exact-solver runs (tol 1e-10). The chain's error is its
discretisation, O(a^2) with a = 2/(N - 1), plus a stretching error O(f/EA)
(EA = 1e4 by default: ~0.4 % in P here) and a loading-speed lag; the
tolerances below follow from those, measured on N = 9, 17, 33."""

import numpy as np
import pytest

from elastica_bvp import load_scene, run

PHI = 110.0


def exact(ends, path):
    return run({"arch": {"phi_deg": PHI}, "ends": ends, "load": {"path": path},
                "solver": {"tol": 1e-10, "follow": "symmetric"}})


def chain(ends, path, nodes, **opts):
    return run({"arch": {"phi_deg": PHI}, "ends": ends, "load": {"path": path},
                "solver": {"model": "chain"}, "chain": {"nodes": nodes, "samples": 4, **opts}})


def test_chain_converges_to_the_exact_elastica_as_N_grows():
    """Pinned ends, dy = 0.05: the error in P falls ~4x per halving of a (second
    order), and the Richardson extrapolation of N = 17, 33 is within the
    stretching error of the exact P."""
    ends, path = {"support": "pinned"}, [0.0, 0.05]
    P = exact(ends, path).points["P"][-1]
    err = {}
    for n in (9, 17, 33):
        r = chain(ends, path, n, rate=0.05, damping=5.0, settle=1e-6)
        assert r.status == 0, r.message
        assert r.points["settled"][-1] is True
        assert r.points["residual"][-1] < 1e-6
        err[n] = r.points["P"][-1] / P - 1
    assert abs(err[9]) > abs(err[17]) > abs(err[33])
    assert 2.5 < err[17] / err[33] < 4.5
    assert abs(err[33]) < 0.025
    rich = (4 * (1 + err[33]) - (1 + err[17])) / 3 - 1
    assert abs(rich) < 0.01 and abs(rich) < abs(err[33]) / 3


def test_chain_slips_by_amontons_coulomb_like_the_exact_solver():
    """mu = 0.2 at 110 deg unfolds from the start: the chain's ends slide outward with
    f_x = -mu f_y exactly, and P, dx at dy = 0.05 match the exact ones to the
    chain's error at N = 33."""
    ends, path = {"support": "friction", "mu": 0.2}, [0.0, 0.05]
    ex = exact(ends, path).points
    r = chain(ends, path, 33, rate=0.01, damping=1.0, settle=1e-6)
    assert r.status == 0, r.message
    p = r.points
    slipping = np.array([s == "slip_out" for s in p["state"]])
    assert slipping.sum() >= 3
    assert np.allclose(p["fx"][slipping] / p["fy"][slipping], -0.2, rtol=1e-9)
    # the row on arrival at dy = 0.05 (the loading decelerating to rest), then the
    # chain at rest there: a static state of the chain, which need not be the
    # quasi-static one (the ends may slide on a little, and friction relax below mu)
    arrive, rest = p.rows[-2], p.rows[-1]
    assert arrive["dy"] == rest["dy"] == 0.05 and rest["settled"] is True
    assert arrive["P"] == pytest.approx(ex["P"][-1], rel=0.02)
    assert arrive["dx"] == pytest.approx(ex["dx"][-1], rel=0.01)
    assert rest["P"] == pytest.approx(ex["P"][-1], rel=0.03)
    assert abs(rest["fx"]) <= 0.2 * rest["fy"] * (1 + 1e-12)
    # the right and left ends of the symmetric chain agree
    assert p["dx_left"][-1] == pytest.approx(p["dx_right"][-1], rel=1e-6)


def test_a_chain_end_rolled_onto_its_rod_sticks_with_its_contact():
    """160 deg, mu = 1, centred: the exact elastica has the ends roll onto their rods
    (rolling_contact, dy = 0.129) and stay stuck to dy = 0.25, with |fx/fy| far
    inside the cone. The chain rolls too (its end nodes hand their contact to
    the next ones, a substrate_contact, later: an O(a) error at N = 33). Its end
    nodes then unload, slide at their own friction limit and lift, free to move
    with the curling tails. The end's state is its contact's, the node pressed
    hardest: stuck, as Coulomb requires at |fx/fy| < mu / 3. (The chain used to
    take the end node's motion for the end's and reported both ends slipping
    inward at dy = 0.18.)"""
    sc = {"arch": {"phi_deg": 160}, "ends": {"support": "friction", "mu": 1.0},
          "load": {"path": [0.0, 0.25]}}
    ex = run(dict(sc, solver={"tol": 1e-8, "follow": "symmetric"}))
    assert ex.status == 0 and [e["kind"] for e in ex.events] == ["rolling_contact"]
    assert set(ex.points["state"]) == {"stuck"}
    r = run(dict(sc, solver={"model": "chain"}, chain={"nodes": 33}))
    assert r.status == 0, r.message
    (touch,) = [e for e in r.events if e["kind"] == "substrate_contact"]
    assert ex.events[0]["dy"] < touch["dy"] < 0.2
    assert not [e for e in r.events if e["kind"] in ("stick_to_slip", "slip_to_stick")]
    for row in r.points.rows[5:]:
        for end in ("left", "right"):
            assert row[f"state_{end}"] == "stuck"
            assert abs(row[f"fx_{end}"]) < row[f"fy_{end}"] / 3.0
    # the end nodes did move after the roll, with the curling tails, by 30 times
    # the settling creep before it
    before = [row["dx_left"] for row in r.points.rows if row["dy"] < touch["dy"]]
    assert r.points.rows[-1]["dx_left"] > 30 * max(abs(x) for x in before)


def test_chain_snaps_near_the_exact_snap():
    """mu = 0.4 at 110 deg: pinned, then a dynamic snap with a force drop; the snap's
    dy within the N = 17 discretisation error (a few per cent) of the exact one."""
    ends, path = {"support": "friction", "mu": 0.4}, [0.0, 0.4]
    snaps = [e for e in exact(ends, path).events if e["kind"] == "snap"]
    r = chain(ends, path, 17)
    assert r.status == 0, r.message
    csnaps = [e for e in r.events if e["kind"] == "snap"]
    assert len(snaps) == len(csnaps) == 1
    assert csnaps[0]["dy_snap"] == pytest.approx(snaps[0]["dy_snap"], rel=0.05)
    assert csnaps[0]["force_drop"] > 0.5 * csnaps[0]["P_before"]
    assert csnaps[0]["dx_after"] > 0.2 > csnaps[0]["dx_before"]
    assert csnaps[0]["ends_slipping"] == ["left", "right"]     # symmetric: both ends jump
    # the slip onset: one event per end, no flicker, placed to one check (20 steps)
    # rather than to the sample spacing (0.1 here), within the N = 17 error
    onset = [e for e in r.events if e["kind"] == "stick_to_slip" and e["dy"] < csnaps[0]["dy"]]
    assert sorted(e["end"] for e in onset) == ["left", "right"]
    for e in onset:
        assert e["dy"] == pytest.approx(snaps[0]["dy_snap"], rel=0.03)
    # the dynamic landing: ends stuck inside the cone, beyond the quasi-static landing
    # (on the cone's edge): a stuck end can only stay past the slipping equilibrium
    assert csnaps[0]["dx_after"] > snaps[0]["dx_after"]
    landed = [row for row in r.points.rows if row["dy"] >= csnaps[0]["dy"]][0]
    assert landed["state"] == "stuck" and abs(landed["fx"] / landed["fy"]) < 0.4


def test_chain_keys_need_the_chain_model():
    with pytest.raises(ValueError, match="chain.nodes applies to solver.model = 'chain' or "
                                         "solver.dead_end = 'chain' only"):
        load_scene({"arch": {"phi_deg": 90}, "ends": {"support": "pinned"},
                    "chain": {"nodes": 21}})
    with pytest.raises(ValueError, match="load.control must be 'displacement'"):
        load_scene({"arch": {"phi_deg": 90}, "ends": {"support": "pinned"},
                    "load": {"control": "force", "path": [0, 1]}, "solver": {"model": "chain"}})
    with pytest.raises(ValueError, match="chain.nodes must be odd"):
        load_scene({"arch": {"phi_deg": 90}, "ends": {"support": "pinned"},
                    "solver": {"model": "chain"}, "chain": {"nodes": 20}})


def test_chain_time_step_above_the_stability_limit_is_refused():
    with pytest.raises(ValueError, match="chain.dt"):
        chain({"support": "pinned"}, [0.0, 0.01], 9, dt=0.1)


def test_an_off_node_indenter_is_reported():
    """The chain indents its nearest node; when that is not where load.offset asks,
    the run says so in its effects."""
    r = run({"arch": {"phi_deg": PHI}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.01], "offset": 0.077}, "solver": {"model": "chain"},
             "chain": {"nodes": 9, "samples": 2}})
    assert any("nearest node is at +0" in e for e in r.effects["excluded"])
    assert any("indenter held at node 4" in e for e in r.effects["included"])
