"""run(scene): assemble the smallest model the scene needs, follow its path.

Simulate only what the scene calls for: a symmetric scene (centred load,
identical ends) runs on the half arch unless ``solver.model = "full"``;
friction events exist only for friction ends; lift-off only for unilateral
ends (not for pinned hinges or clamps); the self-contact check only where the
arc is deep enough for its halves to meet. The run reports what it included
and what it left out, with why.
"""
from __future__ import annotations

from .chain.model import Chain
from .elastica.full_arch import FullArch
from .elastica.full_arch_collocation import FullArchCollocation
from .elastica.half_arch import HalfArch, HalfArchCollocation
from .elastica.supports import Support, holds_nothing_sideways
from .handoff import back_to_exact, continue_on_chain, dead_end
from .protocol import Driver
from .result import Points, Result
from .scene import load_scene
from .status import ends_named


def _support(end: dict) -> Support:
    # mu = 0 is a frictionless end: "stuck" would need f_x = 0 and a fixed position at once
    if end["support"] == "friction" and end["mu"] == 0.0:
        return Support("frictionless")
    return Support(end["support"], mu=end["mu"] or 0.0, k=end["k"] or 0.0)


def build_model(scene):
    """The physics model for a scene, what it includes, and its contact checks."""
    if scene.model == "chain":
        raise ValueError("solver.model = 'chain' has no continuation model: use run()")
    half = scene.symmetric and scene.model != "full"
    sups = {"left": _support(scene.left), "right": _support(scene.right)}
    if half:
        cls = HalfArchCollocation if scene.method == "collocation" else HalfArch
        model = cls(scene.phi, sups["right"], scene.control, scene.tol,
                    indenter=scene.indenter)
        if scene.method == "auto":
            # the integration error, amplified, must stay below tol
            model.max_amplification = scene.tol / model.rtol
        name = "half_arch (symmetric scene: centred load, identical ends)"
    else:
        cls = FullArchCollocation if scene.method == "collocation" else FullArch
        model = cls(scene.phi, sups, scene.control, scene.tol, scene.s_e, scene.indenter)
        why = ("off-centre load" if scene.offset else
               "different ends" if scene.left != scene.right else "asked for")
        name = f"full_arch ({why})"
    model.shots = scene.shots
    included = ["elastica: exact inextensible; moment-free ends with natural curvature phi/L"
                + ("; clamped ends keep their angle" if any(s.kind == "clamped"
                                                           for s in sups.values()) else "")]
    included.append("shots: closed form (Jacobi elliptic functions), DOP853 where it refuses; "
                    "every point re-checked by DOP853" if scene.shots == "closed" else
                    "shots: DOP853 with variational equations (solver.shots = 'integrate')")
    excluded = []
    # nothing holds the arch sideways: held and free indenters are one problem
    loose = scene.indenter == "free" and all(map(holds_nothing_sideways, sups.values()))
    ends = ("left", "right") if not half else ("both",)
    feet_held_down = False    # an end that could lift, where collocation cannot follow it
    for label in ends:
        sup = sups["right" if label == "both" else label]
        where = ends_named(label)
        if sup.has_friction:
            included.append(f"Amontons-Coulomb friction at {where} (mu = {sup.mu:g}): "
                            "stick/slip events")
        else:
            excluded.append(f"friction events at {where}: {sup.kind}")
        if sup.unilateral:
            # one foot (FullArch.can_lift): the full arch only, which a symmetric run
            # reaches at a sidesway branch point unless it stays symmetric; not under
            # collocation (the full arch's has both feet down, and a half-arch run
            # that sways goes on by it)
            could_lift = ((scene.indenter == "held" or loose)
                          and sup.kind in ("friction", "frictionless", "spring")
                          and not (half and scene.follow == "symmetric"))
            one_foot = could_lift and scene.method != "collocation"
            feet_held_down |= could_lift and not one_foot
            lifted_rod = ("pulled by its spring alone" if sup.kind == "spring"
                          else "stress-free")
            included.append(f"unilateral contact at {where}: lift-off at f_y = 0"
                            + (("; past a sidesway, one end at a time" if half else "")
                               + f"; then on one foot, the lifted rod {lifted_rod}, until it "
                               "touches down" if one_foot else ""))
        else:
            excluded.append(f"lift-off at {where}: a {sup.kind} end holds both ways")
    if scene.protocol == "quasistatic":
        included.append(f"snap rule under {scene.control} control: jump at fixed control at "
                        "a fold, an unstable slip or a subcritical branch point")
    else:
        excluded.append("snap rule: load.protocol = 'arclength' follows the equilibrium curve "
                        "through its folds instead")
    included.append(f"indenter {scene.indenter}: " + ("horizontal position fixed, reaction Q "
                    "reported" if scene.indenter == "held" else "frictionless contact, Q = 0")
                    + ("; nothing holds the arch sideways (both ends have f_x = 0), so its "
                       "rigid slide is fixed by holding the load point where it starts "
                       "(x_p), and Q = 0 follows from the arch's horizontal balance"
                       if loose else ""))
    if half:
        included.append("antisymmetric (sidesway) stability of every symmetric state; at a "
                        "branch point " + ("the run stays on the symmetric branch (follow = "
                                           "symmetric)" if scene.follow == "symmetric" else
                                           "the run switches to the full arch"))
    else:
        included.append("branch points by the sign of the bordered Jacobian's determinant")
    contacts = []
    if scene.substrate:
        contacts.append("substrate")
    else:
        excluded.append("substrate contact away from the ends: contact.substrate = false")
    if not scene.self_contact:
        excluded.append("self-contact check: contact.self = false")
    elif scene.phi_deg > 90.0:
        contacts.append("self")
    else:
        excluded.append("self-contact check: the arc is shallower than a semicircle "
                        "(phi <= 90 deg), its two halves cannot meet")
    if contacts:
        included.append("contact checks (" + ", ".join(contacts) + "), located to tol, where "
                        "the arch would touch "
                        + " or ".join({"substrate": "the substrate", "self": "itself"}[c]
                                      for c in contacts))
    def end_geometry(kinds, name, what, conditions, by_shooting=False):
        """Whether the scene follows an end geometry its ends of these kinds can
        reach on the substrate (shooting only), said either way; ``by_shooting``:
        a collocation run goes on there by shooting."""
        if not scene.substrate or not any(s.kind in kinds for s in sups.values()):
            return False
        if scene.method != "collocation":
            included.append(f"{name}: {what}")
            return True
        if by_shooting:
            included.append(f"{name}: {what}; by shooting from the touch on (the collocation's "
                            f"boundary-value problem has not the {conditions} conditions: "
                            "each row's method says which)")
            return True
        excluded.append(f"{name}: not under solver.method = 'collocation' (its boundary-value "
                        f"problem has the {conditions} conditions); the run stops there")
        return False

    end_geometry(("pinned",), "pressed hinges",
                 "a pinned end whose tangent reaches the substrate is held there by a "
                 "one-sided reaction moment (end_pressed, end_released), and the rod beside "
                 "it lies on the substrate where its curvature reaches 0 (lying_contact, "
                 "lying_released)", "hinge's")
    if end_geometry(("friction", "frictionless"), "rolling contact",
                    "an end whose tangent reaches the substrate rolls on it "
                    "(rolling_contact, unroll)", "tip's"):
        if half and "self" in contacts:
            included.append("touching ends: rolled-up tails that meet on the axis push on each "
                            "other (self_contact followed, ends_separate, unroll at the axis); "
                            "where their push returns to zero with the tails overlapping, the "
                            "right tip slides onto the left tail (the full arch takes over)")
        if "self" in contacts:
            # the full arch runs the scene, takes over at a branch point, or from
            # touching ends whose tails would overlap
            included.append("a tip meeting the other end's rolled tail, or a rolled tip on the "
                            "other arm (full arch): whether the contact can hold or release "
                            "there, friction and contact together; a hold is followed "
                            "(N_contact) until the push returns to zero or the contact point "
                            "reaches an end of the rod it rests on")
    if end_geometry(("spring",), "rolling spring ends",
                    "a spring end whose tangent reaches the substrate lifts its tip, which "
                    "the spring pulls, and touches the substrate behind it at a frictionless "
                    "rolling contact (rolling_contact, unroll; on the full arch, which takes "
                    "over from the half arch there); on a symmetric arch, the lifted tips "
                    "that meet on the axis push on each other (self_contact with ends "
                    "'tips', ends_separate)", "tip's") and "self" in contacts:
        included.append("a rolled spring end's lifted tip meeting the other arm's loaded rod "
                        "(full arch): held there as a rolled friction tip is (self_contact "
                        "with ends 'tip on arm'), the spring pulling it, until the push "
                        "returns to zero")
    end_geometry(("clamped", "pinned", "frictionless", "spring", "friction"), "rod on substrate",
                 "an arm's rod that touches the substrate between its end and the load point "
                 "is held there by a point force (full arch: substrate_contact with ends "
                 "'rod on substrate', N_substrate_<end>, T_substrate_<end>) until its push "
                 "returns to zero (substrate_release); frictionless beside a clamp, a hinge, "
                 "a frictionless or a spring end; under a friction end's arm with that end's "
                 "mu, sticking and slipping (state_substrate_<end>, substrate_slip, "
                 "substrate_stick)", "arm's", by_shooting=True)
    if feet_held_down:
        excluded.append("one foot after a lift-off: not under solver.method = 'collocation' on "
                        "the full arch (its conditions have both feet down); the run ends at "
                        "the lift-off")
    excluded.append("other contacts stop the run, located and named: away from the ends "
                    "where no model holds the rod, the arms meeting on the full arch, or "
                    "touching tips that would slide past each other")
    effects = {"included": included, "excluded": excluded, "contacts": contacts}
    return model, name, effects, contacts


def _chain_effects(scene, sim) -> dict:
    ch = sim.chain
    included = [f"discrete chain (paper Sec. II A): N = {ch.n} nodes, a = {ch.a:.4g}, stretching "
                f"EA = {scene.chain['stretch']:g}, bending against the natural turning angle",
                f"damped explicit dynamics: symplectic Euler, dt = {sim.dt:.4g}, damping "
                f"{scene.chain['damping']:g}, loading speed {scene.chain['rate']:g}, paused "
                "while the chain snaps; settled at every waypoint",
                f"indenter {scene.indenter} at node {sim.c} (s = {sim.s_c:+.4g}"
                + (f", asked {scene.s_e:+.4g}" if abs(sim.s_c - scene.s_e) > 1e-12 else "")
                + ")",
                ("substrate: harmonic repulsion on every node; rolling and lying contact followed"
                 if scene.substrate else "substrate under the end nodes only "
                 "(contact.substrate = false)")]
    excluded = []
    for end in ("left", "right"):
        sup = getattr(scene, end)
        if sup["support"] == "friction" and sup["mu"]:
            included.append(f"Amontons-Coulomb friction on the {end} half's contact nodes "
                            f"(mu = {sup['mu']:g}), exact zero-velocity stick rule")
        else:
            excluded.append(f"friction at the {end} end: {sup['support']}"
                            + (" (mu = 0)" if sup["support"] == "friction" else ""))
    if ch.self_contact:
        included.append("self-avoidance: harmonic repulsion between non-neighbours nearer than "
                        f"{ch.d0:.4g}" + (" (a)" if ch.d0 == ch.a else " (less than a: the "
                                          "stress-free arch has pairs nearer than a)"))
    else:
        excluded.append("self-avoidance: " + ("contact.self = false" if not scene.self_contact
                                             else "phi <= 90 deg, the halves cannot meet"))
    if scene.offset and abs(sim.s_c - scene.s_e) > 0.05 * abs(scene.s_e):
        excluded.append(f"the asked indenter position s = {scene.s_e:+.4g}: the nearest node is "
                        f"at {sim.s_c:+.4g}; choose chain.nodes so that (s + 1)(N - 1)/2 is "
                        "close to an integer")
    excluded.append("exactness: the chain's error is its discretisation (O(a^2)), finite "
                    "stretching stiffness and finite loading speed, not a tolerance")
    return {"included": included, "excluded": excluded, "contacts": ["substrate"]
            + (["self"] if ch.self_contact else [])}


def chain_name(sim) -> str:
    """The model's name for a scene run on the chain (``solver.model = "chain"``)."""
    return f"chain ({sim.chain.n} nodes, damped explicit dynamics)"


def solver_settings(scene) -> dict:
    """The scene's solver settings, as a run's ``solver`` table reports them before
    what the run used (methods, steps, shot counts) is added."""
    return {"method": scene.method, "tol": scene.tol, "model": scene.model,
            "follow": scene.follow, "dead_end": scene.dead_end,
            "max_force": scene.max_force, "shots": scene.shots}


def run_chain(scene, progress=None) -> Result:
    """The scene on the paper's discrete chain (``solver.model = "chain"``)."""
    from .chain.dynamics import ChainRun, Options
    scene = load_scene(scene)
    sim = ChainRun(scene, Options(**scene.chain), progress=progress).run()
    solver = {"model": "chain", **scene.chain, "dt_used": sim.dt, "steps": sim.steps,
              "simulated_time": sim.steps * sim.dt, "methods_used": ["chain"]}
    return Result(scene=scene, points=Points(sim.rows), events=sim.events,
                  status=sim.status, message=sim.message, model=chain_name(sim),
                  effects=_chain_effects(scene, sim), solver=solver,
                  wall_time=sim.wall_time,
                  _states=[(sim.chain, z) for z in sim.states], _shape_fn=_shape)


# what hands a symmetric scene from the half arch to the full arch, as the model's
# name says it
TAKEOVER = {"branch_point": "the branch point", "rolling_contact": "the spring ends' roll",
            "self_contact": "the tips' slide onto a tail"}


def _taken_over(drv) -> str:
    """Where the full arch took over from the half arch (a branch point, a spring
    end's roll, touching tips sliding onto a tail), for the model's name, and
    where the half arch came back (a sway that rejoined the symmetric branch);
    or ''. Each change is named by the last event before the row it begins at."""
    models = [r.get("model") for r in drv.points]
    if "full" not in models:
        return ""

    def last_before(row, keep):
        found = [e for e in drv.events
                 if keep(e) and drv.event_rows.get(id(e), len(models)) <= row]
        return found[-1] if found else None

    def takeover(row):
        e = last_before(row, lambda e: e["kind"] in TAKEOVER and not e.get("rejoined"))
        return f" from {TAKEOVER[e['kind']]} (dy = {e['dy']:.6g})" if e else " later"

    i = models.index("full")
    out = "; full_arch" + takeover(i)
    changed = False
    for j in range(i + 1, len(models)):
        m = models[j]
        if m not in ("half", "full") or m == models[j - 1]:
            continue
        changed = True
        if m == "half":
            e = last_before(j, lambda e: e.get("rejoined"))
            dy = e["dy"] if e else drv.points[j]["dy"]
            out += (f", half_arch again from dy = {dy:.6g} (the sway rejoined the "
                    "symmetric branch)")
        else:
            out += ", full_arch again" + takeover(j)
    return out if changed else out + " on"


def run(scene, progress=None) -> Result:
    """Follow a scene's loading path; see ``Result`` for what comes back.

    Examples
    --------
    >>> from elastica_bvp import run
    >>> r = run({"arch": {"phi_deg": 110}, "ends": {"support": "pinned"},
    ...          "load": {"path": [0.0, 0.01]}})
    >>> r.status, r.points["state"][-1]
    (0, 'pinned')
    """
    scene = load_scene(scene)
    if scene.model == "chain":
        return run_chain(scene, progress)
    model, name, effects, contacts = build_model(scene)
    drv = Driver(model, scene.path, scene.tol, progress=progress,
                 fallback=(scene.method == "auto"), contacts=contacts,
                 follow=scene.follow, protocol=scene.protocol,
                 max_force=scene.max_force).run()
    states = _detach(drv)
    if isinstance(model, HalfArch):
        name += _taken_over(drv)
    solver = {**solver_settings(scene),
              "methods_used": sorted({r["method"] for r in drv.points}),
              "integrator_rtol": model.rtol, "steps": drv.steps,
              "shot_counts": dict(model.shot_counts)}
    rows, events, status, message = drv.points, drv.events, drv.status, drv.message
    wall, unstable = drv.wall_time, drv.unstable
    if scene.dead_end == "chain" and dead_end(status, events):
        rows, events, states, status, message, name, wall, unstable = _through_dead_ends(
            scene, drv, states, contacts, progress, name, effects, solver)
    elif scene.dead_end == "chain":
        effects["excluded"].append("the chain (solver.dead_end = 'chain'): no dead end met")
    elif dead_end(status, events):
        # say what can go on from here: the user need not know the option exists
        message += DEAD_END_ADVICE
    return Result(scene=scene, points=Points(rows), events=events,
                  status=status, message=message, model=name,
                  effects=effects, solver=solver, wall_time=wall,
                  unstable=[Points(b) for b in unstable if b],
                  _states=states, _shape_fn=_shape)


# the end of a dead end's message under solver.dead_end = "stop"
DEAD_END_ADVICE = (" Only dynamics can say what happens next: solver.dead_end = 'chain' "
                   "follows it on with the discrete chain.")


def _detach(drv) -> list:
    """A driver's (model, u) per row, taken off its rows (and its unstable branches'),
    which go out as plain tables."""
    states = [(row.pop("_model"), row.pop("_u")) for row in drv.points]
    for branch in drv.unstable:
        for row in branch:
            row.pop("_u", None)
            row.pop("_model", None)
    return states


MAX_HANDBACKS = 4      # round trips exact -> chain -> exact in one run (each costs a jump)


def _through_dead_ends(scene, drv, states, contacts, progress, name, effects, solver):
    """The rest of the path after an exact run's dead end: on the chain, and, with
    solver.hand_back, on the exact elastica again once the chain has landed from
    its jump (handoff.py); as often as dead ends come, up to MAX_HANDBACKS."""
    rows, events, wall = list(drv.points), list(drv.events), drv.wall_time
    message, backs, unstable = drv.message, [], list(drv.unstable)
    sups = {"left": _support(scene.left), "right": _support(scene.right)}
    solver.update(exact_status=drv.status, methods_used=solver["methods_used"] + ["chain"])
    while True:
        taken = {}

        def on_landing(sim, z, dy):
            if not scene.hand_back or len(backs) >= MAX_HANDBACKS:
                return False
            m, u, ev = back_to_exact(scene, sim, z, dy, sups)
            if m is None:         # among the chain's events, where it happened
                sim.events.append({"kind": "handback_declined", "dy": float(dy),
                                   "P": float(sim.rows[-1]["P"]), "reason": ev})
                return False
            taken.update(model=m, u=u, event=ev)
            return True

        sim, handoff = continue_on_chain(scene, drv, states, progress, on_landing)
        rows, events = rows + sim.rows, events + [handoff] + sim.events
        states = states + [(sim.chain, z) for z in sim.states]
        wall += sim.wall_time
        # unrelaxed, the chain starts with a jolt: its first rows are not a continuation
        start = ("" if handoff["relaxed"] else
                 f", starting out of balance by {handoff['balance']:.2e} of the force scale "
                 f"(the hand-off found no balance of the chain near the exact state)")
        message = (f"{message} From dy = {handoff['dy']:.6g} on, the discrete chain "
                   f"(N = {sim.chain.n}) followed the dynamics (solver.dead_end = 'chain')"
                   f"{start}: ")
        name += f"; chain ({sim.chain.n} nodes, damped dynamics) from dy = {handoff['dy']:.6g} on"
        solver.setdefault("handoff_dy", handoff["dy"])
        solver["chain"] = {**scene.chain, "dt_used": sim.dt,
                           "steps": solver.get("chain", {}).get("steps", 0) + sim.steps}
        if not backs:
            chain = _chain_effects(scene, sim)
            effects["included"].append("at the dead end, the discrete chain: " + "; ".join(
                chain["included"]))
            effects["excluded"] += [f"on the chain: {e}" for e in chain["excluded"]]
        if sim.handed_back is None:
            return (rows, events, states, sim.status, message + sim.message, name, wall,
                    unstable)
        # the exact elastica again, from the chain's landing, along the rest of its path
        dy, ahead = sim.handed_back
        back = taken["event"]
        backs.append(back)
        solver.setdefault("handback_dy", []).append(back["dy"])
        if len(backs) == 1:
            effects["included"].append(
                "the hand-back (solver.hand_back): the exact elastica resumes where the chain "
                "has landed from its jump, its equilibrium found by Newton from the chain's")
        drv = Driver(taken["model"], [dy] + list(ahead), scene.tol, progress=progress,
                     fallback=False, contacts=contacts, follow=scene.follow,
                     protocol=scene.protocol,
                     max_force=scene.max_force).run(start=(taken["model"], taken["u"]))
        states, rows = states + _detach(drv), rows + drv.points
        events += [back] + drv.events
        wall += drv.wall_time
        unstable += drv.unstable
        solver["steps"] += drv.steps
        for k, v in taken["model"].shot_counts.items():
            solver["shot_counts"][k] = solver["shot_counts"].get(k, 0) + v
        message += (f"it landed from its jump at dy = {dy:.6g}, and the exact elastica took "
                    f"the path back (P = {back['P']:.6g} exact, {back['P_chain']:.6g} on the "
                    f"chain): {drv.message}")
        name += f"; full_arch again from dy = {dy:.6g} on"
        solver["methods_used"] = sorted(set(solver["methods_used"])
                                        | {r["method"] for r in drv.points})
        if not dead_end(drv.status, drv.events):
            return rows, events, states, drv.status, message, name, wall, unstable


def _shape(state, n):
    """(x, y) of a stored state: an exact model's (model, u), or a chain's (chain, z)."""
    owner, q = state
    if isinstance(owner, Chain):
        return q.real.copy(), q.imag.copy()
    return owner.shape(q, n)
