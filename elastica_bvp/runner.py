"""run(scene): assemble the smallest model the scene needs, follow its path.

Simulate only what the scene calls for: the symmetric scene (centred load,
identical ends) runs on the half arch; friction events exist only for
friction ends; lift-off only for unilateral ends (not for pinned hinges).
The run reports what it included and what it left out, with why.
"""
from __future__ import annotations

from .elastica.half_arch import HalfArch, HalfArchCollocation
from .elastica.supports import Support
from .protocol import Driver
from .result import Points, Result
from .scene import load_scene


def build_model(scene):
    """The physics model for a scene, and a description of what it includes."""
    sup = Support(scene.support, mu=scene.mu or 0.0, k=scene.k or 0.0)
    cls = HalfArchCollocation if scene.method == "collocation" else HalfArch
    model = cls(scene.phi, sup, scene.control, scene.tol, sup.initial_mode())
    included = ["elastica: exact inextensible, moment-free ends, natural curvature phi/L"]
    excluded = []
    if sup.has_friction:
        included.append(f"Amontons-Coulomb friction at the ends (mu = {scene.mu:g}): "
                        "stick/slip switching events")
    else:
        excluded.append(f"friction events: ends are {scene.support}")
    if sup.unilateral:
        included.append("unilateral contact at the ends: lift-off event at f_y = 0")
    else:
        excluded.append("lift-off: pinned ends are bilateral hinges")
    included.append(f"snap rule under {scene.control} control: jump at fixed control at a "
                    "fold or an unstable slip")
    contacts = ["substrate"]
    if scene.phi_deg > 90.0:
        contacts.append("self")
    else:
        excluded.append("self-contact check: the arc is shallower than a semicircle "
                        "(phi <= 90 deg), its halves cannot cross the symmetry axis")
    included.append("contact checks (" + ", ".join(contacts) + "): the run stops, "
                    "located to tol, where the arch would touch " +
                    " or ".join({"substrate": "the substrate", "self": "itself"}[c]
                                for c in contacts))
    excluded.append("antisymmetric (sidesway) stability: not checked yet; symmetric branch only")
    effects = {"included": included, "excluded": excluded, "contacts": contacts}
    return model, effects, contacts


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
    model, effects, contacts = build_model(scene)
    drv = Driver(model, scene.path, scene.tol, progress=progress,
                 fallback=(scene.method == "auto"), contacts=contacts).run()
    states = [row.pop("_u") for row in drv.points]
    for branch in drv.unstable:
        for row in branch:
            row.pop("_u", None)
    solver = {"method": scene.method, "tol": scene.tol,
              "methods_used": sorted({r["method"] for r in drv.points}),
              "integrator_rtol": model.rtol, "steps": drv.steps}
    return Result(scene=scene, points=Points(drv.points), events=drv.events,
                  status=drv.status, message=drv.message,
                  model="half_arch (symmetric scene: centred load, identical ends)",
                  effects=effects, solver=solver, wall_time=drv.wall_time,
                  unstable=[Points(b) for b in drv.unstable if b],
                  _states=states, _shape_fn=lambda u, n: model.shape(u, n))
