"""run(scene): assemble the smallest model the scene needs, follow its path.

Simulate only what the scene calls for: a symmetric scene (centred load,
identical ends) runs on the half arch unless ``solver.model = "full"``;
friction events exist only for friction ends; lift-off only for unilateral
ends (not for pinned hinges or clamps); the self-contact check only where the
arc is deep enough for its halves to meet. The run reports what it included
and what it left out, with why.
"""
from __future__ import annotations

from .elastica.full_arch import FullArch
from .elastica.half_arch import HalfArch, HalfArchCollocation
from .elastica.supports import Support
from .protocol import Driver
from .result import Points, Result
from .scene import load_scene


def _support(end: dict) -> Support:
    # mu = 0 is a frictionless end: "stuck" would need f_x = 0 and a fixed position at once
    if end["support"] == "friction" and end["mu"] == 0.0:
        return Support("frictionless")
    return Support(end["support"], mu=end["mu"] or 0.0, k=end["k"] or 0.0)


def build_model(scene):
    """The physics model for a scene, what it includes, and its contact checks."""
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
        model = FullArch(scene.phi, sups, scene.control, scene.tol, scene.s_e, scene.indenter)
        why = ("off-centre load" if scene.offset else
               "different ends" if scene.left != scene.right else "asked for")
        name = f"full_arch ({why})"
    included = ["elastica: exact inextensible; moment-free ends with natural curvature phi/L"
                + ("; clamped ends keep their angle" if any(s.kind == "clamped"
                                                           for s in sups.values()) else "")]
    excluded = []
    ends = ("left", "right") if not half else ("both",)
    for label in ends:
        sup = sups["right" if label == "both" else label]
        where = "both ends" if label == "both" else f"{label} end"
        if sup.has_friction:
            included.append(f"Amontons-Coulomb friction at the {where} (mu = {sup.mu:g}): "
                            "stick/slip events")
        else:
            excluded.append(f"friction events at the {where}: {sup.kind}")
        if sup.unilateral:
            included.append(f"unilateral contact at the {where}: lift-off at f_y = 0")
        else:
            excluded.append(f"lift-off at the {where}: a {sup.kind} end holds both ways")
    if scene.protocol == "quasistatic":
        included.append(f"snap rule under {scene.control} control: jump at fixed control at "
                        "a fold, an unstable slip or a subcritical branch point")
    else:
        excluded.append("snap rule: load.protocol = 'arclength' follows the equilibrium curve "
                        "through its folds instead")
    included.append(f"indenter {scene.indenter}: " + ("horizontal position fixed, reaction Q "
                    "reported" if scene.indenter == "held" else "frictionless contact, Q = 0"))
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
        included.append("contact checks (" + ", ".join(contacts) + "): the run stops, "
                        "located to tol, where the arch would touch "
                        + " or ".join({"substrate": "the substrate", "self": "itself"}[c]
                                      for c in contacts))
    excluded.append("contact followed past its onset (rolling or lying on the substrate, "
                    "ends pressed together): the run stops there")
    effects = {"included": included, "excluded": excluded, "contacts": contacts}
    return model, name, effects, contacts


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
    model, name, effects, contacts = build_model(scene)
    drv = Driver(model, scene.path, scene.tol, progress=progress,
                 fallback=(scene.method == "auto"), contacts=contacts,
                 follow=scene.follow, protocol=scene.protocol).run()
    states = [(row.pop("_model"), row.pop("_u")) for row in drv.points]
    for branch in drv.unstable:
        for row in branch:
            row.pop("_u", None)
            row.pop("_model", None)
    if "FullArch" in drv.models_used and isinstance(model, HalfArch):
        name += "; full_arch from the branch point on"
    solver = {"method": scene.method, "tol": scene.tol, "model": scene.model,
              "follow": scene.follow,
              "methods_used": sorted({r["method"] for r in drv.points}),
              "integrator_rtol": model.rtol, "steps": drv.steps}
    return Result(scene=scene, points=Points(drv.points), events=drv.events,
                  status=drv.status, message=drv.message, model=name,
                  effects=effects, solver=solver, wall_time=drv.wall_time,
                  unstable=[Points(b) for b in drv.unstable if b],
                  _states=states, _shape_fn=lambda st, n: st[0].shape(st[1], n))
