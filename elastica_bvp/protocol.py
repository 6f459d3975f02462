"""Loading protocols: waypoints of the control, friction switching, snaps, branch points.

The driver walks a list of control waypoints (dy under displacement control,
P under force control). Between waypoints it continues the current branch by
pseudo-arclength; an event ends a stretch and is acted on here. Every
end-specific event carries ``end`` ("left", "right", or "both" on the half
arch, whose one end stands for two):

* ``stick_to_slip``: a stuck end reached ``|f_x| = mu f_y``; its condition is
  switched to slip in the direction ``f_x`` pushes it, and the run restarts
  from the located point (a COCO-style ``stick2slip`` restart).
* ``slip_to_stick``: a slipping end's velocity reversed, or the loading did
  (a turning waypoint); the end sticks where it is.
* ``snap``: the admissible path turns back in the control. That is a fold of
  the current branch, a slip that can only start backwards ("unstable
  slip"), or a subcritical branch point. The arch jumps at fixed control to
  the next admissible equilibrium on the continued branch at the same control,
  and loading continues from there. The unstable stretch followed to find the
  landing is kept apart (``Result.unstable``): it is never reported as an
  equilibrium path. Ends may start or stop slipping during the jump.
* ``branch_point``: a symmetric state loses stability to an antisymmetric
  (sidesway) mode. By default the run switches onto the bifurcating branch
  (the full arch); with ``follow = "symmetric"`` it records the point and
  stays on the symmetric branch, which is then unstable past it. Unloading
  back through it rejoins the symmetric branch (branch_rules.py).
* ``lift_off``: ``f_y`` returned to 0 at a unilateral end; the run ends. On a
  snap's search it means no landing lies ahead (status -2).
* ``substrate_contact`` / ``self_contact``: the arch would touch the substrate
  away from its ends, or itself; the run stops there (status 2), and the
  event's ``where`` gives the arc lengths and the point (contact_rules.py).

Which modes the ends take at a point, and so whether a snap is due, is decided
in friction_rules.py; contact transitions in contact_rules.py.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .branch_rules import BranchRules
from .contact_rules import ContactRules
from .friction_rules import FrictionRules
from .elastica.arch import verifies_in_batch, verify_many
from .elastica.supports import slip_sign, state_name
from .numerics.continuation import Continuation, ContinuationError, Event, tangent
from .status import TERMINATION_MESSAGES   # status codes, scipy style

# the events of an end's own contact that change its geometry (contact_rules.py), and
# what the transitions record
GEOMETRY_SWITCHES = ("unpress", "unlie", "unroll", "substrate_contact", "touch_down")
GEOMETRY_EVENTS = ("end_pressed", "end_released", "lying_contact", "lying_released",
                   "rolling_contact", "unroll", "lift_off", "touch_down")

# Step sizes in scaled arclength (unknowns divided by their natural sizes).
DS_START, DS_MAX = 0.02, 0.15
DS_MIN = 1e-10
MAX_STEPS = 20000       # per run: beyond, the path is not going anywhere
MAX_SNAP_LENGTH = 50.0  # scaled arclength allowed to find a snap's landing


class Driver(FrictionRules, ContactRules, BranchRules):
    """Follow an arch model along waypoints; collects points and events."""

    stop_message = TERMINATION_MESSAGES[2]
    stall_message = TERMINATION_MESSAGES[-1]

    def __init__(self, model, waypoints, tol: float, progress=None, fallback: bool = False,
                 contacts=("substrate",), follow: str = "bifurcating",
                 protocol: str = "quasistatic", stop_at_snap: bool = False,
                 max_force: float | None = None):
        self.m = model
        self.stop_at_snap = stop_at_snap
        self.max_force = max_force     # displacement control: stop once P reaches it
        # "arclength": follow the equilibrium curve through its folds, no jumps
        self.jumps = protocol == "quasistatic"
        self.tol = tol
        self.wp = [float(w) for w in waypoints]
        self.progress = progress
        self.fallback = fallback
        self.contacts = tuple(contacts)
        self.follow = follow
        self.points, self.events, self.unstable = [], [], []
        self.steps = 0
        self.status, self.message = None, None
        self.models_used = [type(model).__name__]
        self.leg = 1                   # the waypoint being loaded toward
        self._current = None           # the problem last being settled (for messages)
        self._last_model = None

    # -- recording -----------------------------------------------------------
    def _end_label(self, prob, end):
        return "both" if prob.symmetric else end

    def _record(self, prob, u, branch="stable", info=None, t=None):
        """One row of the points table; ``t``, the path's unit tangent at u (scaled),
        gives the row its ``stiffness``, dP/d dy along the path (+-inf where the path
        is vertical): also the direction the figure's curve takes there."""
        obs = prob.observe(u)
        row = {"dy": obs["dy"], "P": obs["P"], "fx": obs["fx_right"], "fy": obs["fy_right"],
               "dx": obs["dx_right"], "theta_end": obs["theta_end_right"], "Q": obs["Q"],
               "x_p": obs["x_p"], "model": "half" if prob.symmetric else "full",
               # shooting points are re-checked at the end of the run, in one batch
               "residual": None if verifies_in_batch(prob) else prob.verified_residual(u),
               "method": prob.method_used,
               "_u": np.array(u, dtype=float), "_model": prob}
        if self._last_model is not None and self._last_model is not prob:
            # a retired model keeps its rows (for the shapes), not its evaluation cache
            self._last_model._cache.clear()
        self._last_model = prob
        for end in ("left", "right"):
            src = "right" if prob.symmetric else end
            for k in ("fx", "fy", "dx"):
                row[f"{k}_{end}"] = obs[f"{k}_{end}"]
            row[f"state_{end}"] = state_name(prob.modes[src], prob.supports[src].kind)
            for geometry in ("pressed", "lying"):     # a hinge held on the substrate
                if src in self._ends_in(prob, geometry):
                    row[f"state_{end}"] = geometry
            if prob.modes[src] == "lifted":             # one foot: the tip's height
                row[f"lift_{end}"] = obs[f"lift_{end}"]
        row["state"] = row["state_right"]
        for key in ("s_contact", "s_contact_left", "s_contact_right", "N_tips", "N_contact"):
            if key in obs:          # only where the geometry has them (rolling, touching)
                row[key] = obs[key]
        if info:
            row.update(info)
        if t is not None:
            self._slope(row, prob, u, t)
        (self.points if branch == "stable" else self.unstable[-1]).append(row)
        return row

    @staticmethod
    def _slope(row, prob, u, t):
        v = np.asarray(t) * prob.scale
        ddy, dP = float(prob.gradient(u, "dy") @ v), float(prob.gradient(u, "P") @ v)
        row["stiffness"] = dP / ddy if ddy != 0 else math.copysign(math.inf, dP)

    def _slope_at_start(self, prob, u, t):
        """A row recorded before its path's tangent was known (the start, the first
        point of a new branch) takes the slope of the path that leaves it."""
        row = self.points[-1] if self.points else None
        if row is not None and "stiffness" not in row and np.array_equal(row["_u"], u):
            self._slope(row, prob, u, t)

    def _event(self, kind, prob, u, end=None, **extra):
        obs = prob.observe(u)
        ev = {"kind": kind, "dy": obs["dy"], "P": obs["P"]}
        if end is not None:
            ev["end"] = self._end_label(prob, end)
            e = "right" if prob.symmetric else end
            ev.update(fx=obs[f"fx_{e}"], fy=obs[f"fy_{e}"], dx=obs[f"dx_{e}"])
        else:
            ev.update(fx=obs["fx_right"], fy=obs["fy_right"], dx=obs["dx_right"])
        ev.update(extra)
        self.events.append(ev)
        return ev

    # -- events of a model ------------------------------------------------------
    def _end_events(self, prob):
        ev = []
        for end in prob.ends:
            sup, mode = prob.supports[end], prob.modes[end]
            obs = prob.observe
            if sup.has_friction and mode == "stuck":
                for slip in self._slips(prob):
                    ev.append(Event(f"{slip}:{end}", lambda u, t, e=end, sl=slip, sp=sup:
                                    sp.friction_margin(self._end_forces(obs(u), e))[sl], -1))
            sgn = slip_sign(mode)
            if sgn:
                ev.append(Event(f"slip_to_stick:{end}", lambda u, t, e=end, sgn=sgn:
                                sgn * self._rate(prob, u, t, f"dx_{e}"), -1))
            if sup.unilateral and mode != "lifted":
                ev.append(Event(f"lift_off:{end}", lambda u, t, e=end: obs(u)[f"fy_{e}"], -1))
        ev += self._contact_events(prob)
        for kind in self.contacts:
            # the full arch's self gap has an exact sign but not a continuous
            # magnitude across the crossing (self_gap.py): bisect it
            ev.append(Event(f"{kind}_contact",
                            lambda u, t, kind=kind: prob.contact_gaps(u)[kind], -1,
                            bisect=kind == "self" and not prob.symmetric))
        if prob.symmetric and prob.indenter is not None and prob.checks_sidesway:
            ev.append(Event("branch_point", lambda u, t: prob.antisymmetric_det(u), 0))
        elif not prob.symmetric:
            ev.append(Event("branch_point", lambda u, t: self._bordered_det(prob, u, t), 0))
        return ev

    @staticmethod
    def _bordered_det(prob, u, t):
        """Sign of det [J; t] (scaled): constant through folds, flips at branch points."""
        _, J = prob.residual_jacobian(u)
        return float(np.linalg.det(np.vstack([J * prob.scale / prob.residual_scale[:, None], t])))

    def _force_cap(self, prob):
        """The max_force event, where the scene asks for one (displacement control)."""
        if self.max_force is None or prob.control != "displacement":
            return []
        return [Event("max_force", lambda v, tt: prob.observe(v)["P"] - self.max_force, 1)]

    def _engine(self, prob, u, t, events, ds=DS_START):
        return Continuation(prob, u, t * prob.scale, tol=self.tol, ds=ds, ds_min=DS_MIN,
                            ds_max=DS_MAX, events=events, detect_folds=True)

    # -- the run -------------------------------------------------------------------
    def run(self, start=None):
        """Follow the waypoints from the stress-free arch; or, with ``start`` =
        (model, u), from the equilibrium u of model at the first waypoint (the
        chain's hand-back, handoff.py)."""
        t0 = time.perf_counter()
        prob, u = start if start is not None else (self.m, self.m.undeformed())
        self._record(prob, u)
        lam = float(u[prob.lam_index()]) if start is not None else 0.0
        prev_d = 0
        try:
            for self.leg, target in enumerate(self.wp[1:], start=1):
                d = 1 if target > lam else -1
                if prev_d and d != prev_d:
                    prob = self._restick(prob, u, "loading reversed")
                prev_d = d
                prob, u = self._segment(prob, u, d, target)
                if self.status is not None:
                    break
                lam = target
            else:
                self.status = 0
        except ContinuationError as exc:
            self.status, self.message = -1, f"{TERMINATION_MESSAGES[-1]} {exc}"
            why = getattr(self._current, "refused", None)
            if why:         # the corrector failed because the shots cannot reach tol
                self.message += f" Why: {why}."
        except np.linalg.LinAlgError:
            # a singular bordered Jacobian: the tangent is not defined (a rigid mode,
            # or a higher-order singular point the engine does not resolve)
            self.status = -4
            self.message = (f"{TERMINATION_MESSAGES[-4]} After the last point, "
                            f"dy = {self.points[-1]['dy']:.6g}.")
            self.message += self._no_horizontal_hold(self._current)
        if self.message is None:
            self.message = TERMINATION_MESSAGES[self.status]
        self._verify_rows()
        over = [r for r in self.points if not r["residual"] <= self.tol]    # NaN too
        if over:    # never a silent miss: say which points are good to less than tol
            worst = max(over, key=lambda r: np.nan_to_num(r["residual"], nan=np.inf))
            self.message += (f" {len(over)} of {len(self.points)} points exceed tol on the "
                             f"independent re-check (largest {worst['residual']:.2e} at dy = "
                             f"{worst['dy']:.6g}): the shooting is ill-conditioned there, and "
                             "they hold to that residual only.")
        self.wall_time = time.perf_counter() - t0
        return self

    @staticmethod
    def _no_horizontal_hold(p) -> str:
        """Why a free indenter with both ends slipping has no path ('' otherwise)."""
        if (p is None or p.symmetric or getattr(p, "indenter", "") != "free"
                or not all(slip_sign(p.modes[e]) for e in p.ends)):
            return ""
        return (" Both ends slip and the free indenter holds nothing horizontally (Q = 0): "
                "the two friction forces balance only for equal end loads, so this mode "
                "pair has no regular path (load.indenter = 'held' restrains it).")

    def _verify_rows(self):
        """Every row's independent residual, all re-checks in one batch (verify_many)."""
        rows = [r for r in self.points if r["residual"] is None]
        rows += [r for branch in self.unstable for r in branch if r["residual"] is None]
        for r, res in zip(rows, verify_many([(r["_model"], r["_u"]) for r in rows])):
            r["residual"] = res

    def _restick(self, prob, u, reason):
        obs = prob.observe(u)
        for end in prob.ends:
            if slip_sign(prob.modes[end]):
                prob = prob.with_modes({end: "stuck"}, {end: obs[f"dx_{end}"]})
                self._event("slip_to_stick", prob, u, end=end, reason=reason)
        return prob

    def _segment(self, prob, u, d, target):
        """Load from u toward target; returns the problem and point where it ended."""
        last = t_keep = None
        while True:
            prob, t, stable = self._settle(prob, u, d, t=t_keep, last=last)
            last = t_keep = None
            if not stable and self.jumps:
                prob, u = self._snap_or_fallback(prob, u, t, d)
                if self.status is not None:
                    return prob, u
                continue
            other = "P" if prob.control == "displacement" else "dy"
            eng = self._engine(prob, u, t, [
                Event("waypoint", lambda v, tt: d * (target - v[-1]), -1),
                Event("limit_point", lambda v, tt: self._rate(prob, v, tt, other), 0),
            ] + self._end_events(prob) + self._force_cap(prob))
            self._slope_at_start(prob, u, eng.point.tangent)
            while True:
                if self.steps >= MAX_STEPS:
                    self.status = -3
                    return prob, u
                before = eng.point
                t_before = before.tangent
                try:
                    st = eng.step()
                except ContinuationError:
                    if not (self.fallback and prob.method == "shooting"
                            and hasattr(prob, "as_collocation")
                            and not any(self._ends_in(prob, g)
                                        for g in ("rolling", "pressed"))):
                        raise
                    # solver.method = "auto": collocation takes over where the
                    # shooting corrector stalls (large forces: ill-conditioned IVP)
                    prob = prob.as_collocation(u)
                    self._event("method_switch", prob, u, to=prob.method_used)
                    break
                self.steps += 1
                u = st.point.u
                self._record(prob, u, info={"newton_iters": st.point.newton_iters,
                                            **st.point.info}, t=st.point.tangent)
                if self.progress:
                    self.progress(float(u[-1]), len(self.points))
                ev = st.event
                if ev is None:
                    # the path moved on: earlier contact transitions are no cycle
                    # (a cycle repeats one at a point without a step between)
                    self._transitions = ()
                    retuned = getattr(prob, "for_large_forces", None) and prob.for_large_forces(u)
                    if retuned:
                        # large forces: each end's rod shot in more, shorter pieces,
                        # and the forces' working scales following them
                        prob, u, switched = retuned
                        if switched:
                            self._event("method_switch", prob, u, pieces=prob.pieces,
                                        to=prob.method_used)
                        break
                    continue
                kind, _, end = ev.partition(":")
                if kind == "waypoint":
                    return prob, u
                if kind in ("slip_out", "slip_in"):
                    if self._at_waypoint(prob, u, target):
                        # unloaded to rest, the cone shrinks to a point and round-off
                        # crosses its edge: the waypoint is reached, not a friction limit
                        return prob, u
                    prob = prob.with_modes({end: kind})
                    self._event("stick_to_slip", prob, u, end=end, direction=kind)
                    last = end
                    t_keep = None if self.jumps else st.point.tangent
                    break
                if kind == "slip_to_stick":
                    prob = prob.with_modes({end: "stuck"}, {end: prob.observe(u)[f"dx_{end}"]})
                    self._event("slip_to_stick", prob, u, end=end, reason="slip velocity reversed")
                    t_keep = None if self.jumps else st.point.tangent
                    break
                moved = self._contact_transition(kind, end, prob, u, d)
                if moved is not None:          # rolling, unrolling, touching, separating
                    prob, u, t_keep, stopped = moved
                    if stopped:
                        return prob, u
                    if self._transition_cycle(kind, end, prob, u):
                        folded = self._contact_fold(prob, u, d)
                        if folded is None:
                            return prob, u
                        prob, u = folded
                        t_keep = None
                        if self.status is not None:
                            return prob, u
                    break
                if kind.endswith("_contact"):
                    self._contact_stop(kind, prob, u)
                    return prob, u
                if kind == "lift_off":
                    if self._at_waypoint(prob, u, target):
                        return prob, u      # the contact force vanishes at the waypoint itself
                    lifted, v, t_up = self._lift(prob, u, end, d)
                    if lifted is not None:          # on one foot (held indenter)
                        if self._transition_cycle(kind, end, lifted, v):
                            return lifted, v
                        prob, u = lifted, v
                        if t_up[-1] * d < 0:
                            # the tip rises only with the loading undone: on two feet the
                            # end would pull, on one it would sink; the branches join as
                            # a fold's two halves do, and the arch jumps
                            self._event("fold", prob, u, end=end, at="lift-off")
                            if not self.jumps:
                                t_keep = t_up
                                break
                            prob, u = self._snap(prob, u, t_up, d, cause="fold")
                            if self.status is not None:
                                return prob, u
                        break
                    self._event("lift_off", prob, u, end=end)
                    self.status = 1
                    self.message = TERMINATION_MESSAGES[1] + v
                    return prob, u
                if kind == "max_force":
                    self._event("max_force", prob, u, max_force=self.max_force)
                    self.status = 4
                    return prob, u
                if kind == "limit_point":
                    self._event("limit_point", prob, u,
                                of="P" if prob.control == "displacement" else "dy")
                    continue
                if kind == "fold":
                    back = self._rejoin_symmetric(prob, u, d, t_before)
                    if back is not None:
                        prob, u, t_keep = back
                        if self.status is not None:
                            return prob, u
                        break
                    self._event("fold", prob, u)
                    if not self.jumps:
                        continue
                    prob, u = self._snap(prob, u, st.point.tangent, d, cause="fold")
                    if self.status is not None:
                        return prob, u
                    break
                if kind == "branch_point" and self._jumped(prob, u, eng, before, st):
                    u = before.u
                    continue
                if kind == "branch_point":
                    prob, u, t_new = self._branch(prob, u, t_before, d)
                    if self.status is not None:
                        return prob, u
                    if t_new is None:          # stayed on the symmetric branch
                        eng.point = st.point   # carry on with the same engine
                        continue
                    t_keep = t_new
                    if t_new[-1] * d < 0 and self.jumps:   # subcritical: the branch turns back
                        t_keep = None
                        prob, u = self._snap(prob, u, t_new, d, cause="branch point",
                                             lam_star=self.events[-1]["dy" if prob.control
                                                                      == "displacement" else "P"])
                        if self.status is not None:
                            return prob, u
                    break

    @staticmethod
    def _at_waypoint(prob, u, target) -> bool:
        return abs(u[-1] - target) <= 1e-6 * prob.lam_scale

    # -- snaps -----------------------------------------------------------------------
    def _snap(self, prob, u, t, d, cause, lam_star=None, route=None):
        """Jump at fixed control from u to the next admissible equilibrium on the
        continued branch at the same control.

        Friction is tested along the continued branch as if it were crossed
        slowly: an end that reaches its friction limit on the way starts to slip,
        a slipping end whose motion reverses sticks. A crossing of the control is
        a landing only if it is admissible (see ``_inadmissible``); an
        inadmissible crossing is recorded as ``landing_rejected`` and passed.

        Where an end starts to slip while another slips already, the other one
        sticks if it would move backwards (``_others_stick``). That strict route
        can meet a point where an end can neither slip nor stick; then the jump
        is searched again without that rule, the route of the sequential rules,
        whose path need not obey friction everywhere (the snap says so). A search
        in which the rule never acted is not repeated: it would be the same.
        """
        n_events, n_unstable = len(self.events), len(self.unstable)
        prob1, u1, acted = self._jump(prob, u, t, d, cause, lam_star, route, strict=True)
        if self.status != -2 or not acted:
            return prob1, u1
        self._rewind(n_events, n_unstable)
        return self._jump(prob, u, t, d, cause, lam_star, route, strict=False)[:2]

    def _rewind(self, n_events, n_unstable):
        """Take back a jump search that found no landing: its events, its unstable
        stretch and its stop."""
        del self.events[n_events:]
        del self.unstable[n_unstable:]
        self.status = self.message = None

    def _jump(self, prob, u, t, d, cause, lam_star, route, strict):
        """One search for the snap's landing (see ``_snap``): (problem, point,
        whether the strict rule stuck an end on the way)."""
        acted = False
        before = prob.observe(u)
        lam_star = before["lam"] if lam_star is None else lam_star
        self.unstable.append([])
        # the branch from where the snap starts, and the slope it leaves with
        self._record(prob, u, branch="unstable", t=t)
        length = 0.0
        switched_at = set()     # (modes, point) of every mode switch on the way
        rejected = []           # the crossings of the control that were no landing
        while True:
            key = (tuple(sorted(prob.modes.items())), self._geometry_key(prob),
                   tuple(np.round(u / prob.scale, 9)))
            if key in switched_at and self.events and self.events[-1]["kind"] in (
                    GEOMETRY_EVENTS):
                # a state passed before, in the same geometry: the branches the search
                # followed through the contact transitions close in a loop
                self._no_landing(f"The search from control {lam_star:.6g} came back, through "
                                 "contact transitions, to a state it had passed (dy = "
                                 f"{prob.observe(u)['dy']:.6g}): the branches it follows "
                                 "close in a loop without a landing.")
                return prob, u, acted
            if key in switched_at:
                # the stick/slip rules cycle at one point (an end on its cone's edge,
                # at rest): the jump has no admissible way on
                self.status = -2
                ends = sorted({e["end"] for e in self.events[-2:] if e.get("during") == "snap"
                               and e["kind"] in ("stick_to_slip", "slip_to_stick")})
                who = " and ".join(f"the {e} end" for e in ends) or "an end"
                self.message = (f"{TERMINATION_MESSAGES[-2]} The stick/slip rules cycle at "
                                f"dy = {prob.observe(u)['dy']:.6g} during the jump from "
                                f"control {lam_star:.6g}: at its friction limit, {who} "
                                "would move backwards if it slipped and leave its cone if "
                                "it stuck, so statics gives the jump no route on.")
                return prob, u, acted
            switched_at.add(key)
            events = [Event("landing", lambda v, tt: d * (v[-1] - lam_star), 0)]
            events += [e for e in self._end_events(prob)
                       if not e.name.startswith("branch")]
            if getattr(prob, "indenter", None) == "free" and prob.control == "displacement":
                # a frictionless point contact cannot pull: beyond P = 0 the arch would
                # leave the indenter, and no state on is a landing
                events.append(Event("indenter_lift_off", lambda v, tt: prob.observe(v)["P"], -1))
            eng = self._engine(prob, u, t, events)
            switched = False
            while length < MAX_SNAP_LENGTH and self.steps < MAX_STEPS:
                st = eng.step()
                self.steps += 1
                length += st.arclength
                v = st.point.u
                self._record(prob, v, branch="unstable", t=st.point.tangent,
                             info={"newton_iters": st.point.newton_iters, **st.point.info})
                kind, _, end = (st.event or "").partition(":")
                if kind == "landing" and st.point.tangent[-1] * d > 0:
                    why = self._inadmissible(prob, v, st.point.tangent)
                    if why:
                        self._event("landing_rejected", prob, v, reason=why)
                        rejected.append(f"dy = {prob.observe(v)['dy']:.6g}: {why}")
                        continue
                    return prob, self._landed(prob, v, st, before, cause, route), acted
                if kind in ("slip_out", "slip_in"):
                    prob = prob.with_modes({end: kind})
                    self._event("stick_to_slip", prob, v, end=end, direction=kind,
                                during="snap")
                    t = self._oriented(prob, v, st.point.tangent, end, slip_sign(kind))
                    if strict:
                        p1, t = self._others_stick(prob, v, t, end, slip_sign(kind))
                        acted |= p1 is not prob
                        prob = p1
                    rigid = self._no_horizontal_hold(prob)
                    if rigid:
                        # both ends at their limits, so under equal loads: the only way
                        # on is a rigid sideways slide at fixed load, which lands nowhere
                        self.status = -2
                        self.message = (f"{TERMINATION_MESSAGES[-2]} The jump from control "
                                        f"{lam_star:.6g} brings the {end} end to its friction "
                                        f"limit too (dy = {prob.observe(v)['dy']:.6g}): the "
                                        "path on is a rigid sideways slide at fixed load."
                                        + rigid)
                        return prob, v, acted
                    u, switched = v, True
                    break
                if kind == "slip_to_stick":
                    prob = prob.with_modes({end: "stuck"}, {end: prob.observe(v)[f"dx_{end}"]})
                    self._event("slip_to_stick", prob, v, end=end, during="snap",
                                reason="slip velocity reversed")
                    t = tangent(prob, v, st.point.tangent)
                    u, switched = v, True
                    break
                if kind in GEOMETRY_SWITCHES:
                    # an end's own contact changes on the way (a hinge pressed or let go,
                    # the rod beside it lying down or lifting, a tip rolling): the search
                    # goes on in the new geometry, into it
                    n_ev = len(self.events)
                    moved = self._contact_transition(kind, end, prob, v, d)
                    if moved is not None and not moved[3]:
                        for e in self.events[n_ev:]:
                            e["during"] = "snap"
                        prob, u = moved[0], moved[1]
                        t = self._entering(prob, u, st.point.tangent[-1])
                        switched = True
                        break
                if kind.endswith("_contact"):
                    self._contact_stop(kind, prob, v, f" The jump from control {lam_star:.6g} "
                                       "reaches this contact before any landing.", during="snap")
                    return prob, v, acted
                if kind == "indenter_lift_off":
                    self._event("indenter_lift_off", prob, v, during="snap")
                    self._no_landing(f"The jump from control {lam_star:.6g} reaches P = 0 "
                                     f"(dy = {prob.observe(v)['dy']:.6g}) before any landing: "
                                     "the free indenter would have to pull on the arch.")
                    return prob, v, acted
                if kind == "lift_off":
                    n_ev = len(self.events)
                    lifted, w, t_up = self._lift(prob, v, end, st.point.tangent[-1])
                    if lifted is not None:      # on one foot (held indenter): search on
                        for e in self.events[n_ev:]:
                            e["during"] = "snap"
                        prob, u, t = lifted, w, t_up
                        switched = True
                        break
                    # beyond, the end would pull on the substrate: no state on is a landing
                    self._event("lift_off", prob, v, end=end, during="snap")
                    label = self._end_label(prob, end)
                    where = "both ends" if label == "both" else f"the {label} end"
                    self._no_landing(f"The jump from control {lam_star:.6g} reaches fy = 0 "
                                     f"at {where} (dy = {prob.observe(v)['dy']:.6g}) before "
                                     "any landing: the path on would pull on the substrate."
                                     + w)
                    return prob, v, acted
            if switched:
                continue
            self.status = -2
            self.message = (f"{TERMINATION_MESSAGES[-2]} Searched {length:.3g} of scaled "
                            f"arclength from control {lam_star:.6g}."
                            + (f" Crossings rejected: {'; '.join(rejected[:3])}." if rejected
                               else "")
                            + self._no_horizontal_hold(prob))
            return prob, u, acted

    def _no_landing(self, why):
        """Stop the run: a snap found no landing (-2), and why."""
        self.status = -2
        self.message = f"{TERMINATION_MESSAGES[-2]} {why}"

    def _snap_or_fallback(self, prob, u, t, d):
        """A snap from an unstable slip along the route ``_settle`` chose; if it finds
        no landing and the one-end-at-a-time rules had another route, along that."""
        fallback, n_unstable = self._fallback, len(self.unstable)
        u0 = u
        prob, u = self._snap(prob, u0, t, d, cause="unstable slip",
                             route="joint" if fallback else "sequential")
        if self.status != -2 or fallback is None:
            return prob, u
        first = self.message
        n_events, (prob, t, _) = fallback
        self._rewind(n_events, n_unstable)
        prob, u = self._snap(prob, u0, t, d, cause="unstable slip",
                             route="sequential, the joint route found no landing")
        if self.status == -2:
            self.message += f" (The joint friction rule's route: {first})"
        return prob, u

    def _landed(self, prob, v, st, before, cause, route=None):
        if self.stop_at_snap:
            self.status = 3
        after = prob.observe(v)
        ev = self._event("snap", prob, v, cause=cause, dy_snap=before["dy"],
                         P_before=before["P"], P_after=after["P"],
                         dx_before=before["dx_right"], dx_after=after["dx_right"],
                         force_drop=before["P"] - after["P"])
        ev["ends_slipping"] = [self._end_label(prob, e) for e in prob.ends
                               if slip_sign(prob.modes[e])]
        ev["path_obeys_friction"] = self._path_obeys_friction(self.unstable[-1], prob)
        if route:       # how the modes of an unstable slip were chosen (friction_rules.py)
            ev["route"] = route
        if not prob.symmetric:
            ev.update(dx_left_before=before["dx_left"], dx_left_after=after["dx_left"],
                      dx_right_before=before["dx_right"], dx_right_after=after["dx_right"])
        self._record(prob, v, info={"landing": True, "newton_iters": st.point.newton_iters,
                                    **st.point.info}, t=st.point.tangent)
        return v

    def _inadmissible(self, prob, u, t):
        """Why the equilibrium at u cannot be a landing, or '' if it can."""
        obs = prob.observe(u)
        for end in prob.ends:
            sup, mode = prob.supports[end], prob.modes[end]
            if sup.unilateral and mode != "lifted" and obs[f"fy_{end}"] < 0:
                return f"{end} end would pull on the substrate (fy < 0)"
            if sup.has_friction and mode == "stuck" and \
                    abs(obs[f"fx_{end}"]) > sup.mu * obs[f"fy_{end}"] + 100 * self.tol * prob.f:
                return f"{end} end outside its friction cone"
            sgn = slip_sign(mode)
            if sgn and sgn * self._rate(prob, u, t, f"dx_{end}") < 0:
                return f"{end} end would slip against its friction"
        # the search follows its contact transitions, so its geometry holds; a guard
        # against a landing past a transition that was not located
        for fn in self._margins(prob):
            if fn(u, t) < -100 * self.tol:
                return "a contact's margin is negative (a geometry it has left)"
        return ""
