"""Small-indentation phase and snap prediction from the exact elastica.

``small_indentation_phase`` solves the exact half arch at one small indentation
(dy = dy_rel * h): first with the ends stuck; if |f_x| > mu f_y there, with the
ends slipping the way f_x pushes them, and the slip must then move the ends that
way. It is the exact solver's answer to the paper's Fig. 2a question, with its
own evidence (residual, force ratio), and it is cheap enough for dense maps.

``predict_snap`` follows the pinned (hinge-hinge) branch until |f_x/f_y| = mu,
as the paper suggests, then applies the landing rule of ``protocol``. It stops
at the first snap instead of loading on.
"""
from __future__ import annotations

import math

import numpy as np

from .elastica.half_arch import HalfArch
from .elastica.supports import Support
from .numerics.continuation import newton, tangent
from .protocol import Driver

PHASE_OF_MODE = {"stuck": "pinning", "slip_out": "unfolding", "slip_in": "folding"}


def _check(phi_deg, mu):
    for name, v in (("phi_deg", phi_deg), ("mu", mu)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"{name} must be a finite number, got {v!r}")
    if not 0.0 < phi_deg < 180.0:
        raise ValueError(f"phi_deg must be in (0, 180), got {phi_deg!r}")
    if mu < 0:
        raise ValueError(f"mu must be >= 0, got {mu!r}")


def _solve_at(model, u0, dy, tol):
    """Exact equilibrium of ``model`` at fixed dy, Newton from the tangent predictor."""
    e = np.zeros(4)
    e[-1] = 1.0
    t = tangent(model, u0, e / model.scale)
    pred = u0 + (dy / (t[-1] * model.scale[-1])) * t * model.scale
    out = newton(model, pred, e, tol)          # the row e.(u - pred) = 0 pins dy
    if out is None:
        raise FloatingPointError("Newton did not converge at the small indentation")
    return out[0]


def small_indentation_phase(phi_deg: float, mu: float, tol: float = 1e-6,
                            dy_rel: float = 1e-3) -> dict:
    """Phase ('unfolding' | 'pinning' | 'folding') of the exact elastica at a small indentation.

    >>> small_indentation_phase(110, 0.4)["phase"], small_indentation_phase(110, 0.2)["phase"]
    ('pinning', 'unfolding')
    """
    _check(phi_deg, mu)
    phi = math.radians(phi_deg)
    stuck = HalfArch(phi, Support("friction", mu=mu), "displacement", tol, "stuck")
    u0 = stuck.undeformed()
    dy = dy_rel * stuck.h
    u = _solve_at(stuck, u0, dy, tol)
    obs = stuck.observe(u)
    ratio = obs["fx_right"] / obs["fy_right"]
    out = {"phi_deg": phi_deg, "mu": mu, "dy": dy, "fx_over_fy_stuck": ratio}
    if abs(obs["fx_right"]) <= mu * obs["fy_right"]:
        out.update(phase="pinning", dx=obs["dx_right"], residual=stuck.verified_residual(u))
        return out
    mode = "slip_out" if obs["fx_right"] < 0 else "slip_in"
    slip = stuck.with_modes({"right": mode})
    u = _solve_at(slip, u0, dy, tol)
    o = slip.observe(u)
    consistent = (o["dx_right"] > 0) == (mode == "slip_out")
    out.update(phase=PHASE_OF_MODE[mode] if consistent else "undetermined", dx=o["dx_right"],
               residual=slip.verified_residual(u))
    return out


def predict_snap(phi_deg: float, mu: float, tol: float = 1e-8) -> dict:
    """Where a pinned arch snaps, and what it lands on; no snap if it slips from the start."""
    _check(phi_deg, mu)
    phi = math.radians(phi_deg)
    model = HalfArch(phi, Support("friction", mu=mu), "displacement", tol, "stuck")
    h = model.h
    contacts = ("substrate", "self") if phi_deg > 90 else ("substrate",)
    drv = Driver(model, [0.0, h * (1 - 1e-6)], tol, contacts=contacts, stop_at_snap=True).run()
    first = [e for e in drv.events if e["kind"] in ("stick_to_slip", "snap")]
    out = {"phi_deg": phi_deg, "mu": mu, "tol": tol, "status": drv.status,
           "message": drv.message, "snap": False}
    snaps = [e for e in drv.events if e["kind"] == "snap"]
    if snaps:
        s = snaps[0]
        out.update(snap=True, dy_snap=s["dy_snap"], P_before=s["P_before"],
                   P_after=s["P_after"], force_drop=s["force_drop"],
                   dx_after=s["dx_after"], fx_over_fy_before=-mu,
                   residual=max(r["residual"] for r in drv.points))
    elif first and first[0]["kind"] == "stick_to_slip" and first[0]["dy"] < 1e-9:
        out["message"] = (f"no snap: the ends slip ({first[0]['direction']}) from the start; "
                          "the arch is not in the pinning phase")
    elif drv.status == 0 and not first:
        # the whole push, to the load point's height, stuck: say how near the cone's
        # edge it came, and what else happened on the way
        ratio = max((abs(r["fx"] / r["fy"]) for r in drv.points if r["fy"] > 0), default=0.0)
        seen = "".join(f"; {e['kind']} at dy = {e['dy']:.4g}" for e in drv.events)
        out["message"] = (f"no snap: pushed down to the load point's height (dy = {h:.4g}), "
                          f"the ends stay stuck (largest |fx/fy| = {ratio:.4g} < mu = {mu:g})"
                          f"{seen}")
        out["largest_fx_over_fy"] = ratio
    elif first:
        out["message"] = (f"no snap: the ends start to slip ({first[0]['direction']}) at "
                          f"dy = {first[0]['dy']:.4g} and the path goes on without a jump; "
                          f"then: {drv.message}")
    else:
        out["message"] = f"no snap found before the run ended: {drv.message}"
    return out
