"""Where quasi-statics has no answer, the chain's dynamics (``solver.dead_end = "chain"``).

Some runs of the exact model end where statics cannot say what happens next:
a snap whose search finds no landing, or no route that obeys friction (-2); a
free indenter with both ends slipping, which has no regular path (-4); contact
transitions that cycle at one point (-5); a snap's search that meets a contact
(2) along a path that breaks friction (``dead_end``). Only dynamics can
continue there.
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

A hinge can come back pressed or lying (contact_rules.py). Where the chain's
nodes next to a hinge touch the substrate, the rod lies there: the exact loaded
segment starts from the innermost of them. A hinge whose chain tangent has
turned to the substrate (theta >= pi) starts pressed, its curvature the chain's.
An end outside its friction cone is set slipping outward or inward, as its
force points; a hinge whose exact state contradicts its geometry takes the one
it asks for (a hinge turned below the substrate is pressed; a pressed one whose
rod would dip below it lies, one whose moment would pull is a hinge again; a
lying rod with no length left on the substrate is pressed), and Newton solves
again, up to MAX_REPAIRS times. It is taken only where it is admissible
(every unilateral end pressing, every stuck end inside its cone, clear of the
substrate and of itself) and where it is the chain's state, within the chain's
discretisation error: P within 2a of P or of the force scale (a = 2/(N - 1)),
and every node within SHAPE_MATCH a of the exact shape laid on the chain as at
the hand-off. These guard against another branch and are loose against the
chain's own error (~1 % at N = 41, 5 % beside a pressed hinge). P alone would
not do: a swayed chain and the symmetric state can have P within 7 %.
Otherwise the chain goes on, and a ``handback_declined`` event says why.
A lifted or clamped end, a rolled tail, contact away from the ends and force
control are not handed back. Under ``solver.method = "collocation"`` the path
goes on by collocation from the state found (by shooting, here), unless a
hinge is pressed or lying there, which only shooting follows.
"""
from __future__ import annotations

import numpy as np


# the statuses that only dynamics can resolve (status.TERMINATION_MESSAGES)
DYNAMICS_ONLY = (-2, -4, -5)
SHAPE_SAMPLES = 2001        # per arm: the shape's linear interpolation is then ~1e-8 off


def dead_end(status, events) -> bool:
    """Whether quasi-statics has no answer where a run stopped: one of the
    DYNAMICS_ONLY statuses, or a snap's search that reached a contact along a
    path that breaks friction (its last event's ``path_obeys_friction``), which
    no slow motion of the arch follows."""
    return status in DYNAMICS_ONLY or (
        status == 2 and bool(events) and events[-1].get("path_obeys_friction") is False)


def _standing(row, arms=None, near=0.0):
    """For each end that stands on the substrate, its (dx, fy); None for a lifted end
    or one whose tail has rolled (its tip is in the air). A rolled end whose contact
    lies within ``near`` of its tip (``arms``: each arm's length) stands: at a
    fold at the contact's unroll the contact has rolled back to the tip, and a tip left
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


def _end_segments(z, end):
    """An end's last two segments, end first, in its own frame (the left one mirrored)."""
    if end == "right":
        return z[-1] - z[-2], z[-2] - z[-3]
    return -np.conj(z[0] - z[1]), -np.conj(z[1] - z[2])


def _end_angle(z, end):
    """An end's tangent angle in its own frame, clockwise from +x, extrapolated from
    the chain's last two segments (O(a^2)). The turn between them is taken as their
    quotient's angle, and the angle on [-pi/2, 3 pi/2): an end's tangent points down
    into the substrate (theta in (0, pi)) or, pressed, along it (pi), which would
    otherwise straddle the branch cut of np.angle."""
    d1, d2 = _end_segments(z, end)
    theta = float(-np.angle(d1) - 0.5 * np.angle(d1 / d2))
    return theta + 2.0 * np.pi if theta < -0.5 * np.pi else theta


def _end_curvature(z, end, a):
    """An end's curvature, from the turn between its last two segments (O(a))."""
    d1, d2 = _end_segments(z, end)
    return -float(np.angle(d1 / d2)) / a


def _lying_runs(touching, n):
    """For each end, the innermost node of the run of touching nodes that starts beside
    it (the rod lying on the substrate next to the end); and the touching nodes in
    no such run (a contact away from the ends)."""
    rest, runs = set(touching), {}
    for end, i, step in (("left", 1, 1), ("right", n - 2, -1)):
        first = i
        while i in rest:
            rest.discard(i)
            i += step
        if i != first:
            runs[end] = i - step
    return runs, rest


def _hinge_geometry(model, u, end):
    """The hinge's geometry at u ("hinge", "pressed" or "lying") and the one the exact
    state asks for instead, if it contradicts its own: a hinge turned below the
    substrate is pressed; a pressed hinge whose rod beside it would dip below the
    substrate (kappa_end < 0) lies, and one whose reaction moment would pull
    (kappa_end > phi) is a hinge again; a lying rod with no length left on the
    substrate is pressed (contact_rules.py, the same transitions as on a run)."""
    k = 0 if end == "right" else 3
    if end in model.lying_ends:
        return "lying", ("pressed" if model.lie_margin(u, end) <= 0.0 else None)
    if end in model.pressed_ends:
        return "pressed", ("lying" if u[k] <= 0.0 else
                           "hinge" if model.press_margin(u, end) <= 0.0 else None)
    return "hinge", ("pressed" if u[k] >= np.pi else None)


def _is_hinge(model, end) -> bool:
    """A hinge the exact model can press and lay down (pressed or lying already, or not)."""
    return end in model.pressed_ends or model.can_press(end)


def _set_geometry(model, u, end, geometry, q=None):
    """The model and unknowns with this hinge in ``geometry``, its q set if given."""
    k = 0 if end == "right" else 3
    now = _hinge_geometry(model, u, end)[0]
    if now == "lying":
        model, u = model.switch_lying(u, end)
    if geometry == "hinge" and end in model.pressed_ends:
        model, u = model.switch_pressed(u, end)
    if geometry in ("pressed", "lying") and end not in model.pressed_ends:
        model, u = model.switch_pressed(u, end)
    if geometry == "lying":
        model, u = model.switch_lying(u, end)
    if q is not None:
        u[k] = q
    return model, u


MAX_REPAIRS = 4      # re-solves of the hand-back as ends change mode or geometry
# How far, in node spacings a, the chain's nodes may be from the exact shape laid on
# the chain: its indented node may be a/2 off the exact load point and a contact is
# resolved to a node (the hand-backs of the sweeps are 0.01 a to 0.8 a off; a swayed
# chain handed to the symmetric state, 3 a to 4.5 a)
SHAPE_MATCH = 2.0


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
    lying, away = _lying_runs(o["touching"], sim.chain.n)
    if away:
        return None, None, "the chain touches the substrate away from its ends"
    if o["dmin"] is not None and o["dmin"] < sim.chain.d0:
        return None, None, "the chain touches itself"
    model = FullArch(scene.phi, sups, scene.control, scene.tol, scene.s_e, scene.indenter)
    model.shots = scene.shots
    for end in lying:
        if not model.can_press(end):
            return None, None, (f"the chain's {end} end lies on the substrate, which the "
                                f"hand-back builds only beside a hinge")
    x_p = model.x_p0 + (row["x_p"] - sim.z0[sim.c].real if scene.indenter == "free" else 0.0)
    if model.loose:
        # nothing holds this arch sideways, and its model holds the load point
        # where it stands: where the chain has slid it (a rigid slide, which
        # changes no force), not where the push began
        model.slide_gauge = x_p
    u0 = np.array([_end_angle(z, "right"), row["fx_right"], row["fy_right"],
                   _end_angle(z, "left"), row["fx_left"], row["fy_left"], x_p, dy])
    a = sim.chain.a
    for end in sups:
        if end in lying:
            # the loaded segment runs from the load point to the innermost node on
            # the substrate (within a node spacing of where the exact rod leaves it)
            s_c = -1.0 + lying[end] * a
            model, u0 = _set_geometry(model, u0, end, "lying",
                                      s_c - scene.s_e if end == "right" else scene.s_e - s_c)
        elif model.can_press(end) and u0[0 if end == "right" else 3] >= np.pi:
            model, u0 = _set_geometry(model, u0, end, "pressed",
                                      min(max(_end_curvature(z, end, a), 0.0), scene.phi))
    modes = {e: ("spring" if sups[e].kind == "spring" else
                 "free" if sups[e].kind == "frictionless" else "stuck") for e in sups}
    dx = {e: row[f"dx_{e}"] for e in sups}
    pin = np.zeros(len(u0))
    pin[model.lam_index()] = 1.0               # the row pin.(u - u0) = 0 keeps dy
    tried = set()
    for _ in range(MAX_REPAIRS):
        # stuck, then each end outside its cone set slipping and each hinge whose
        # geometry the exact state contradicts set in the one it asks for
        m = model.with_modes(modes, dx)
        out = newton(m, u0, pin, scene.tol)
        if out is None:
            return None, None, "Newton found no exact equilibrium near the chain's state"
        u, iters = out[0], out[1]
        obs = m.observe(u)
        slips = {e: ("slip_out" if obs[f"fx_{e}"] < 0 else "slip_in") for e in sups
                 if sups[e].has_friction and modes[e] == "stuck"
                 and abs(obs[f"fx_{e}"]) > sups[e].mu * obs[f"fy_{e}"]}
        shapes = {e: g for e in sups if _is_hinge(m, e)
                  for g in [_hinge_geometry(m, u, e)[1]] if g}
        if not slips and not shapes:
            break
        key = (tuple(sorted({**modes, **slips}.items())), tuple(sorted(shapes.items())))
        if key in tried:
            break
        tried.add(key)
        modes.update(slips)       # fx < 0 resists an outward slip (supports.condition)
        model, u0 = m, np.array(u)
        for e, g in shapes.items():
            model, u0 = _set_geometry(model, u0, e, g)
    if slips or shapes:        # still contradicted after MAX_REPAIRS, or a repair repeated
        return None, None, "no state of the ends (stick/slip, hinge geometry) fits the chain's"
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
    # P alone does not tell branches apart (a symmetric state and the chain's swayed
    # one, 0.15 to the side, had P within 7 %): the exact shape, laid on the chain as
    # at the hand-off, must be the chain's node by node
    x, y = m.shape(u, SHAPE_SAMPLES)
    laid = sim.configuration(x, y, dy, obs["x_p"] - m.x_p0 if scene.indenter == "free" else 0.0,
                             _standing(obs))
    apart = float(np.max(np.abs(laid - z)))
    if apart > SHAPE_MATCH * sim.chain.a:
        return None, None, (f"the exact equilibrium found is not the chain's state: a node "
                            f"{apart:.3g} away from the exact shape (more than "
                            f"{SHAPE_MATCH:g} a = {SHAPE_MATCH * sim.chain.a:.3g})")
    geometry = {e: _hinge_geometry(m, u, e)[0] for e in sups if _is_hinge(m, e)}
    event = {"kind": "handback", "dy": float(dy), "P": float(obs["P"]),
             "P_chain": float(row["P"]), "fx": obs["fx_right"], "fy": obs["fy_right"],
             "dx": obs["dx_right"], "modes": dict(modes), "newton_iters": int(iters),
             "residual": float(m.verified_residual(u)), "shape_distance": apart}
    if any(g != "hinge" for g in geometry.values()):
        event["geometry"] = geometry
    for e in m.lying_ends:      # where the exact rod leaves the substrate, and the chain's
        k = 0 if e == "right" else 3
        event[f"s_contact_{e}"] = float(scene.s_e + u[k] if e == "right" else scene.s_e - u[k])
        event[f"s_contact_chain_{e}"] = float(-1.0 + lying[e] * a) if e in lying else None
    if scene.method == "collocation":
        # the path on by the method asked for, seeded with the state found here
        from .elastica.full_arch_collocation import FullArchCollocation
        m = FullArchCollocation.from_shooting(m, u)
    return m, u, event
