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
as ``residual``, and ``ke``. One-way: the run does not return to the exact
model.
"""
from __future__ import annotations


# the statuses that only dynamics can resolve (protocol.TERMINATION_MESSAGES)
DYNAMICS_ONLY = (-2, -4, -5)
SHAPE_SAMPLES = 2001        # per arm: the shape's linear interpolation is then ~1e-8 off


def _standing(row):
    """For each end that stands on the substrate, its (dx, fy); None for a lifted end
    or one whose tail has rolled (its tip is in the air)."""
    out = {}
    for end in ("left", "right"):
        rolled = f"s_contact_{end}" in row or "s_contact" in row
        out[end] = None if rolled or row[f"fy_{end}"] <= 0.0 else (row[f"dx_{end}"],
                                                                   row[f"fy_{end}"])
    return out


def continue_on_chain(scene, drv, states, progress=None):
    """Follow the rest of ``drv``'s path on the chain, from its last equilibrium.

    Returns the chain run and the hand-off event.
    """
    from .chain.dynamics import ChainRun, Options
    model, u = states[-1]
    row = drv.points[-1]
    sim = ChainRun(scene, Options(**scene.chain), progress=progress)
    x, y = model.shape(u, SHAPE_SAMPLES)
    z = sim.configuration(x, y, row["dy"], row["x_p"] - drv.points[0]["x_p"],
                          _standing(row))
    z, balance, relaxed = sim.relax(z, row["dy"])
    path = [row["dy"]] + list(drv.wp[drv.leg:])
    sim.run(start=(z, row["dy"], path))
    first = sim.rows[0]
    event = {"kind": "handoff", "dy": row["dy"], "P": row["P"], "P_chain": first["P"],
             "fx": row["fx_right"], "fy": row["fy_right"], "dx": row["dx_right"],
             "exact_status": drv.status, "reason": drv.message, "nodes": sim.chain.n,
             "relaxed": relaxed, "balance": balance}
    for ev in sim.events:
        ev["model"] = "chain"
    return sim, event
