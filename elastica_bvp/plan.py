"""plan(scene): what a run of the scene would simulate, before anything is solved.

A long run (a deep arch pushed far, a sweep's scene on the chain) should not be
the first place a user learns that the scene ran on the full arch, or that the
self-contact check was left out. ``plan`` checks the scene, assembles the model
``run`` would assemble (``runner.build_model``, the same code, so the two cannot
drift apart) and says what it includes and leaves out, with the loading path
and the solver's settings. Nothing is solved and nothing is written.

``plan_sweep`` does the same over a sweep's grid: every point's scene checked,
the models counted, and the effects that only some points include said with
their count, so that a grid that crosses Phi = 90 deg (the self-contact check) or
mixes centred and off-centre loads (half and full arch) says so before it runs.
"""
from __future__ import annotations

import collections
import math
import re

from . import linear
from .handoff import DYNAMICS_ONLY
from .runner import _chain_effects, build_model, chain_name, solver_settings
from .scene import load_scene

# what runner.run adds to a scene's effects under solver.dead_end = "chain", said
# before the run, when it cannot yet know whether a dead end comes
DEAD_END_PLAN = ("at a dead end (where quasi-statics has no answer: status "
                 + ", ".join(str(s) for s in DYNAMICS_ONLY) + ", or a snap's search that "
                 "reaches a contact along a path that breaks friction), the discrete chain "
                 "follows the dynamics (solver.dead_end = 'chain')")
HAND_BACK_PLAN = ("the hand-back (solver.hand_back): the exact elastica resumes where the "
                  "chain has landed from its jump")


def plan(scene) -> dict:
    """What ``run(scene)`` would simulate: the model, its included and excluded
    effects, the loading path and the solver's settings. Raises ValueError, naming
    the key, for a scene ``run`` would refuse.

    For a symmetric scene on friction ends, the linear theory's small-indentation
    phase (``linear.phase``) is given as a preview; the run's own answer is the
    exact one.

    Examples
    --------
    >>> from elastica_bvp.plan import plan
    >>> p = plan({"arch": {"phi_deg": 110}, "ends": {"mu": 0.4}})
    >>> p["model"]
    'half_arch (symmetric scene: centred load, identical ends)'
    >>> p["linear_phase"]
    'pinning'
    """
    scene = load_scene(scene)
    if scene.model == "chain":
        from .chain.dynamics import ChainRun, Options
        sim = ChainRun(scene, Options(**scene.chain))   # sets the chain up, runs nothing
        model = chain_name(sim)
        effects = _chain_effects(scene, sim)
        solver = {"model": "chain", **scene.chain, "dt": sim.dt}
    else:
        _, model, effects, _ = build_model(scene)
        solver = {**solver_settings(scene), "hand_back": scene.hand_back}
        if scene.dead_end == "chain":
            effects["included"].append(DEAD_END_PLAN)
            if scene.hand_back:
                effects["included"].append(HAND_BACK_PLAN)
    out = {"scene": scene.source, "name": scene.name, "model": model,
           "included": effects["included"], "excluded": effects["excluded"],
           "contacts": effects["contacts"],
           "path": {"control": scene.control, "waypoints": list(scene.path),
                    "protocol": scene.protocol, "indenter": scene.indenter,
                    "offset": scene.offset, "height": scene.height},
           "solver": solver}
    if scene.symmetric and scene.support == "friction" and scene.mu is not None:
        out["linear_phase"] = linear.phase(scene.phi, scene.mu)
    else:
        out["linear_phase"] = None
    return out


def describe(p: dict) -> str:
    """The plan as the CLI prints it: a few lines, the effects one per line."""
    path = p["path"]
    unit = "P" if path["control"] == "force" else "dy"
    lines = [f"{p['scene']}: would run on {p['model']}",
             f"  path: {path['control']} control, {unit} through "
             + ", ".join(f"{w:g}" for w in path["waypoints"])
             + f" ({path['protocol']}); indenter {path['indenter']}"
             + (f" at e/R = {path['offset']:g}" if path["offset"] else "")
             + f"; the load point stands {path['height']:.6g} above the substrate"]
    s = p["solver"]
    if s["model"] == "chain":
        lines.append(f"  solver: the discrete chain, dt = {s['dt']:.4g}")
    else:
        lines.append(f"  solver: method {s['method']}, tol {s['tol']:g}, shots {s['shots']}, "
                     f"follow {s['follow']}, dead_end {s['dead_end']}"
                     + ("" if s["max_force"] is None else f", max_force {s['max_force']:g}"))
    if p["linear_phase"]:
        lines.append(f"  linear theory (small indentation): {p['linear_phase']}")
    lines.append("  includes:")
    lines += [f"    - {e}" for e in p["included"]]
    lines.append("  leaves out:")
    lines += [f"    - {e}" for e in p["excluded"]] or ["    (nothing)"]
    return "\n".join(lines)


# what a sweep of kind phase or snap computes at each point (sweep.evaluate)
KIND_PLAN = {
    "phase": "the exact half arch at one small indentation, stuck and then slipping the "
             "way f_x pushes (phases.small_indentation_phase), beside the linear theory's "
             "phase",
    "snap": "the exact half arch's pinned branch until |f_x/f_y| = mu, then the landing "
            "rule (phases.predict_snap)",
    "run": "the whole scene, as `elastica-bvp run` follows it",
}


def _shape_of(effect: str) -> str:
    """An effect with its numbers taken out ("mu = 0.4" -> "mu = ..."): the points
    of a grid that differ only in them share it."""
    return re.sub(r"(?<== )[-+]?[0-9.]+(?:e[-+]?[0-9]+)?", "...", effect)


def plan_sweep(src) -> dict:
    """What a sweep would compute: its points (each point's scene checked, as
    ``load_sweep`` does), and for kind "run" the models the points run on and the
    effects, each with the number of points that include it (or leave it out).
    Raises ValueError, naming the grid point and key, for a sweep that would be
    refused."""
    from .sweep import load_sweep, points, scene_of
    sweep = load_sweep(src)
    out = {"sweep": sweep["source"], "name": sweep["name"], "kind": sweep["kind"],
           "points": math.prod(len(v) for v in sweep["axes"].values()),
           "axes": {k: len(v) for k, v in sweep["axes"].items()},
           "computes": KIND_PLAN[sweep["kind"]]}
    if sweep["kind"] != "run":
        return out
    models, included, excluded = (collections.Counter() for _ in range(3))
    texts = collections.defaultdict(set)     # an effect's shape -> its texts on the grid
    for _, params in points(sweep):
        p = plan(scene_of(sweep, params))
        models[p["model"]] += 1
        for counter, effects in ((included, p["included"]), (excluded, p["excluded"])):
            for e in effects:
                texts[_shape_of(e)].add(e)
            for k in dict.fromkeys(_shape_of(e) for e in effects):   # in the plan's order
                counter[k] += 1

    def named(counter):
        # an effect whose numbers are the same at every point keeps them
        return {next(iter(texts[k])) if len(texts[k]) == 1 else k: c
                for k, c in counter.items()}
    out.update(models=dict(models.most_common()), included=named(included),
               excluded=named(excluded))
    return out


def describe_sweep(p: dict) -> str:
    """The sweep's plan as the CLI prints it: the effects every point shares, then
    those only some points have, with their count."""
    n = p["points"]
    lines = [f"{p['sweep']}: {n} points ("
             + " x ".join(f"{k} {c}" for k, c in p["axes"].items()) + f"), kind {p['kind']}",
             f"  each point: {p['computes']}"]
    if p["kind"] != "run":
        return "\n".join(lines)
    lines.append("  models:")
    lines += [f"    {c:>5} x {m}" for m, c in p["models"].items()]
    for title, effects in (("includes", p["included"]), ("leaves out", p["excluded"])):
        every = [e for e, c in effects.items() if c == n]
        some = [(e, c) for e, c in effects.items() if c < n]
        lines.append(f"  {title}, at every point:")
        lines += [f"    - {e}" for e in every] or ["    (nothing)"]
        if some:
            lines.append(f"  {title}, at some points:")
            lines += [f"    - ({c} of {n}) {e}" for e, c in some]
    return "\n".join(lines)
