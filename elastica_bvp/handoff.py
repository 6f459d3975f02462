"""Where quasi-statics has no answer, the chain's dynamics (``solver.dead_end = "chain"``).

Some runs of the exact model end where statics cannot say what happens next:
a snap whose search finds no landing, or no route that obeys friction (-2); a
free indenter with both ends slipping, which has no regular path (-4); contact
transitions that cycle at one point (-5). Only dynamics can continue there.
With ``solver.dead_end = "chain"`` the run hands its last equilibrium to the
paper's discrete chain and follows the rest of the loading path with the
chain's damped dynamics ([chain] options, chain/dynamics.py).

The hand-off: the chain's nodes are laid on the exact shape, its ends where the
exact ends stand (``ChainRun.configuration``), and the chain's own static balance
is then found from there by Newton's method, with every stuck end held where it
stands (``ChainRun.relax``). The chain thus starts at rest, in balance, within
its discretisation error (O(a^2)) of the exact state; the dynamics decide from
there. The rows after the hand-off are chain
rows (``model = "chain"``), with the chain's evidence: the out-of-balance force
as ``residual``, and ``ke``.

The hand-back (``solver.hand_back``, on by default): once the chain has landed
from its jump and come to rest, the exact elastica takes the path on from there
(``back_to_exact``). Its unknowns are read off the chain (the end angles,
extrapolated from the last two segments, the end forces, the indented point's
abscissa), every end stuck where the chain's stands (a spring or frictionless
end in its own mode), and Newton finds the exact equilibrium at the chain's dy.
An end outside its friction cone there is set slipping outward or inward, as
its force points, and solved again. It is taken only where it is admissible
(every unilateral end pressing, every stuck end inside its cone, clear of the
substrate and of itself) and where it is the chain's state, within the chain's
discretisation error: P within 2a of P or of the force scale (a = 2/(N - 1); a
guard against another branch, loose against the chain's own error, ~1 % at
N = 41). Otherwise the chain goes on, and a ``handback_declined`` event says why.
A lifted or clamped end, contact away from the ends and force control are not
handed back.
"""
from __future__ import annotations

import numpy as np


# the statuses that only dynamics can resolve (status.TERMINATION_MESSAGES)
DYNAMICS_ONLY = (-2, -4, -5)
SHAPE_SAMPLES = 2001        # per arm: the shape's linear interpolation is then ~1e-8 off


def _standing(row, arms=None, near=0.0):
    """For each end that stands on the substrate, its (dx, fy); None for a lifted end
    or one whose tail has rolled (its tip is in the air). A rolled end whose contact
    lies within ``near`` of its tip (``arms``: each arm's length) stands: at a
    contact cycle's dead end the contact has rolled back to the tip, and a tip left
    where the laid-on chain puts it (~1e-3 above the substrate) carries no load,
    so that the chain's balance is not found."""
    out = {}
    for end in ("left", "right"):
        s_c = row.get(f"s_contact_{end}", row.get("s_contact"))
        rolled = s_c is not None and not (arms and arms[end] - s_c <= near)
        out[end] = None if rolled or row[f"fy_{end}"] <= 0.0 else (row[f"dx_{end}"],
                                                                   row[f"fy_{end}"])
    return out


def continue_on_chain(scene, drv, states, progress=None, on_landing=None):
    """Follow the rest of ``drv``'s path on the chain, from its last equilibrium;
    ``on_landing`` as ``ChainRun.run`` takes it (the hand-back).

    Returns the chain run and the hand-off event.
    """
    from .chain.dynamics import ChainRun, Options
    model, u = states[-1]
    row = drv.points[-1]
    sim = ChainRun(scene, Options(**scene.chain), progress=progress)
    x, y = model.shape(u, SHAPE_SAMPLES)
    arms = {"left": 1.0 + scene.s_e, "right": 1.0 - scene.s_e}
    z = sim.configuration(x, y, row["dy"], row["x_p"] - getattr(model, "x_p0", 0.0),
                          _standing(row, arms, sim.chain.a))
    z, balance, relaxed = sim.relax(z, row["dy"])
    path = [row["dy"]] + list(drv.wp[drv.leg:])
    sim.run(start=(z, row["dy"], path), on_landing=on_landing)
    first = sim.rows[0]
    event = {"kind": "handoff", "dy": row["dy"], "P": row["P"], "P_chain": first["P"],
             "fx": row["fx_right"], "fy": row["fy_right"], "dx": row["dx_right"],
             "exact_status": drv.status, "reason": drv.message, "nodes": sim.chain.n,
             "relaxed": relaxed, "balance": balance}
    for ev in sim.events:
        ev["model"] = "chain"
    return sim, event


def _end_angle(z, end):
    """An end's tangent angle in its own frame (the left one mirrored), clockwise
    from +x, extrapolated from the chain's last two segments (O(a^2))."""
    d = (z[-1] - z[-2], z[-2] - z[-3]) if end == "right" else \
        (-np.conj(z[0] - z[1]), -np.conj(z[1] - z[2]))
    t1, t2 = -np.angle(d[0]), -np.angle(d[1])
    return float(t1 + 0.5 * (t1 - t2))


def back_to_exact(scene, sim, z, dy, sups):
    """The exact equilibrium at the chain's state z, at rest at dy, for the ends'
    supports ``sups``: (model, u, event) or (None, None, why not). See the
    module's docstring."""
    from .elastica.full_arch import FullArch
    from .numerics.continuation import newton
    row = sim.rows[-1]
    if scene.control != "displacement":
        return None, None, "the hand-back needs displacement control"
    for end in ("left", "right"):
        if row[f"state_{end}"] == "lifted":
            return None, None, f"the {end} end is lifted on the chain"
        if getattr(scene, end)["support"] == "clamped":
            return None, None, "clamped ends are not handed back"
    o = sim.observe(z, np.zeros_like(z), dy)
    if o["touching"]:
        return None, None, "the chain touches the substrate away from its ends"
    if o["dmin"] is not None and o["dmin"] < sim.chain.d0:
        return None, None, "the chain touches itself"
    model = FullArch(scene.phi, sups, scene.control, scene.tol, scene.s_e, scene.indenter)
    model.shots = scene.shots
    x_p = model.x_p0 + (row["x_p"] - sim.z0[sim.c].real if scene.indenter == "free" else 0.0)
    u0 = np.array([_end_angle(z, "right"), row["fx_right"], row["fy_right"],
                   _end_angle(z, "left"), row["fx_left"], row["fy_left"], x_p, dy])
    modes = {e: ("spring" if sups[e].kind == "spring" else
                 "free" if sups[e].kind == "frictionless" else "stuck") for e in sups}
    dx = {e: row[f"dx_{e}"] for e in sups}
    pin = np.zeros(len(u0))
    pin[model.lam_index()] = 1.0               # the row pin.(u - u0) = 0 keeps dy
    for _ in range(3):     # stuck, then each end outside its cone set slipping
        m = model.with_modes(modes, dx)
        out = newton(m, u0, pin, scene.tol)
        if out is None:
            return None, None, "Newton found no exact equilibrium near the chain's state"
        u, iters = out[0], out[1]
        obs = m.observe(u)
        outside = [e for e in sups if sups[e].has_friction and modes[e] == "stuck"
                   and abs(obs[f"fx_{e}"]) > sups[e].mu * obs[f"fy_{e}"]]
        if not outside:
            break
        for e in outside:      # fx < 0 resists an outward slip (supports.condition)
            modes[e] = "slip_out" if obs[f"fx_{e}"] < 0 else "slip_in"
        u0 = u
    else:
        return None, None, "no stick/slip state of the ends fits the chain's state"
    for e in sups:
        if sups[e].unilateral and obs[f"fy_{e}"] <= 0.0:
            return None, None, f"the exact {e} end would pull on the substrate"
    asked = {"substrate": scene.substrate, "self": scene.self_contact}
    if any(g <= 0.0 for k, g in m.contact_gaps(u).items() if asked.get(k)):
        return None, None, "the exact shape would touch the substrate or itself"
    bound = 2 * sim.chain.a * max(abs(obs["P"]), sim.fscale)
    if abs(obs["P"] - row["P"]) > bound:
        return None, None, (f"the exact equilibrium found (P = {obs['P']:.4g}) is not the "
                            f"chain's (P = {row['P']:.4g})")
    event = {"kind": "handback", "dy": float(dy), "P": float(obs["P"]),
             "P_chain": float(row["P"]), "fx": obs["fx_right"], "fy": obs["fy_right"],
             "dx": obs["dx_right"], "modes": dict(modes), "newton_iters": int(iters),
             "residual": float(m.verified_residual(u))}
    return m, u, event
