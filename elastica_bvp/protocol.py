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
in friction_rules.py; contact transitions in contact_rules.py (touching tips:
tip_contact_rules.py; a rod held on the substrate: rod_contact_rules.py); a
snap's search for its landing in snap_search.py.
"""
from __future__ import annotations

from dataclasses import replace
import math
import time

import numpy as np

from .branch_rules import BranchRules
from .contact_rules import ContactRules
from .rod_contact_rules import RodContactRules
from .tip_contact_rules import TipContactRules
from .friction_rules import FrictionRules
from .snap_search import SnapSearch
from .elastica.arch import verifies_in_batch, verify_many
from .elastica.supports import other_end, slip_sign, state_name
from .numerics.continuation import (Continuation, ContinuationError, Event, bordered_det,
                                   correct_at_control, kernel_is_two, tangent)
from .status import MAX_STEPS, TERMINATION_MESSAGES, ends_named   # status codes, scipy style

# Step sizes in scaled arclength (unknowns divided by their natural sizes).
DS_START, DS_MAX = 0.02, 0.15
# the path's own events, against an end's transitions (friction, contact) met at
# the same point, which go first
PATH_EVENTS = ("branch_point", "fold", "limit_point")
DS_MIN = 1e-10
# a stall's load point this close to the substrate (L = 1) is said with its height
LOW_LOAD_POINT = 1e-3


class Driver(SnapSearch, FrictionRules, ContactRules, TipContactRules, RodContactRules,
             BranchRules):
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
        self.event_rows = {}           # id(event): the rows of the table before it
        self.steps = 0
        self.status, self.message = None, None
        self.models_used = [type(model).__name__]
        self.leg = 1                   # the waypoint being loaded toward
        self._current = None           # the problem last being settled (for messages)
        self._located = None           # the last step's event bracket, if wider than tol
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
        for key in ("s_contact", "s_contact_left", "s_contact_right", "N_tips", "N_contact",
                    "s_substrate_left", "s_substrate_right", "N_substrate_left",
                    "N_substrate_right", "T_substrate_left", "T_substrate_right"):
            if key in obs:          # only where the geometry has them (rolling, touching)
                row[key] = obs[key]
        for end in getattr(prob, "substrate_contacts", ()):    # a rod held on the substrate
            row[f"state_substrate_{end}"] = prob.contact_mode(end)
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

    def _event_state(self, prob, u, end=None) -> dict:
        """An event's numbers at u: dy, P and the end's forces and slip (the right
        end's where the event has none)."""
        obs = prob.observe(u)
        e = "right" if end is None or prob.symmetric else end
        return {"dy": obs["dy"], "P": obs["P"], "fx": obs[f"fx_{e}"], "fy": obs[f"fy_{e}"],
                "dx": obs[f"dx_{e}"]}

    def _event(self, kind, prob, u, end=None, **extra):
        state = self._event_state(prob, u, end)
        ev = {"kind": kind, "dy": state["dy"], "P": state["P"]}
        if end is not None:
            ev["end"] = self._end_label(prob, end)
        ev.update(state)
        ev.update(extra)
        loc = self._located
        if loc is not None and np.isclose(ev["dy"], loc["at"][0], rtol=1e-12, atol=0.0) \
                and np.isclose(ev["P"], loc["at"][1], rtol=1e-12, atol=0.0):
            # recorded at the point the step located: it carries its bracket
            ev["located_within"] = loc["within"]
            self._located = None
        self.events.append(ev)
        self.event_rows[id(ev)] = len(self.points)
        return ev

    # -- events of a model ------------------------------------------------------
    def _end_events(self, prob):
        ev = []
        for end in prob.ends:
            sup, mode = prob.supports[end], prob.modes[end]
            obs = prob.observe
            # (a frictionless tip held on the axis leaves it where its push, f_x, returns
            # to zero: the friction margin at mu = 0)
            if mode == "stuck" and (sup.has_friction or getattr(prob, "at_axis", False)):
                for slip in self._slips(prob):
                    ev.append(Event(f"{slip}:{end}", lambda u, t, e=end, sl=slip, sp=sup:
                                    sp.friction_margin(self._end_forces(obs(u), e))[sl], -1))
            sgn = slip_sign(mode)
            if sgn:
                # the end's own dx guards the step against turning and turning back
                # unseen (two roots of the rate in one step)
                ev.append(Event(f"slip_to_stick:{end}", lambda u, t, e=end, sgn=sgn:
                                sgn * self._rate(prob, u, t, f"dx_{e}"), -1,
                                of=lambda u, e=end, sgn=sgn: sgn * obs(u)[f"dx_{e}"],
                                noise=10 * self.tol))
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
            ev.append(Event("branch_point", lambda u, t: prob.antisymmetric_det(u), 0,
                            scale_free=True))
        elif not prob.symmetric and (not getattr(prob, "gauged", False)
                                     or getattr(prob, "loose", False)):
            # (gauged, the pair's only null direction was the slide, which the gauge
            # fixes: a sway would need the antisymmetric problem singular beyond it,
            # two conditions on a one-parameter path, and the half arch's
            # antisymmetric determinant is identically zero there too; a loose
            # arch's gauge fixes the rigid slide alone, and its sways are the
            # free indenter's own)
            ev.append(Event("branch_point", lambda u, t: bordered_det(prob, u, t), 0,
                            scale_free=True))
        return ev

    def _force_cap(self, prob):
        """The max_force event, where the scene asks for one (displacement control)."""
        if self.max_force is None or prob.control != "displacement":
            return []
        return [Event("max_force", lambda v, tt: prob.observe(v)["P"] - self.max_force, 1)]

    def _engine(self, prob, u, t, events, ds=DS_START, armed=()):
        # a contact gap already negative where a model starts is an overlap, not a
        # state to go on from: the contact fires at once (a tip's roll put the full
        # arch's self gap at -1.4e-5, 170.4 deg at tol 1e-9, and the snap's search
        # went on through the overlap)
        gaps = tuple(f"{kind}_contact" for kind in self.contacts)
        return Continuation(prob, u, t * prob.scale, tol=self.tol, ds=ds, ds_min=DS_MIN,
                            ds_max=DS_MAX, events=events, detect_folds=True, armed=armed,
                            crossed_at_start=gaps)

    def _rate_sign_kept(self) -> bool:
        """Whether a leg's restart keeps the sign of the other load's rate (the
        limit_point event) where it is within the engine's disarm margin: everywhere
        but where that rate vanishes by the restart's nature, on a limit point
        itself or a step off a sway's branch point (P and dy are even in the sway's
        amplitude there). Elsewhere a small rate is a real one: a 126.8 deg arch,
        hinged and on friction (free indenter), stepped off a branch point of no
        symmetry with P's rate within 100 tol of zero, and its P minimum 4e-4 on
        in dy went unseen at tol 1e-6 (seen at 1e-8 and 1e-9)."""
        last = self.events[-1] if self.events else None
        return last is None or not (last["kind"] == "limit_point" or (
            last["kind"] == "branch_point" and last.get("symmetry") != "none"))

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
            self.message += self._on_search(exc) + self._load_point_low(exc)
        except np.linalg.LinAlgError as exc:
            # a singular bordered Jacobian: the tangent is not defined (a rigid mode,
            # or a higher-order singular point the engine does not resolve)
            self.status = -4
            self.message = (f"{TERMINATION_MESSAGES[-4]} After the last point, "
                            f"dy = {self.points[-1]['dy']:.6g}.") + self._on_search(exc)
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

    def _going_round(self) -> str:
        """Where a run that used up its steps went round a loop: the last event met
        before, at the same dy and P (to 1e-6), says so, with the events of one
        round ('' if there is none)."""
        def key(e):
            return (e["kind"], e.get("end"), round(e["dy"], 6), round(e["P"], 6))
        if not self.events:
            return ""
        last = key(self.events[-1])
        before = [i for i, e in enumerate(self.events[:-1]) if key(e) == last]
        if not before:
            return ""
        one = self.events[before[-1] + 1:]
        names = [e["kind"] + (f" ({e['end']})" if e.get("end") else "") for e in one]
        return (f" The path went round a loop: it passed dy = {self.events[-1]['dy']:.6g}, "
                f"P = {self.events[-1]['P']:.6g} {len(before) + 1} times, each round "
                f"meeting {' -> '.join(names)}; its rows repeat.")

    def _mirror_reverses(self, prob, u, t, end) -> list:
        """Where an end's slip reverses on the full arch in a symmetric scene's
        mirror-symmetric state, the other end's, slipping alike, reverses at the
        same point: [that end], where its slip rate is within its event's noise
        (10 tol) of zero, else []. The half arch sticks both at once; one at a time,
        the other end's rate at its own root oriented the path, and by round-off a
        134.1 deg arch on friction (mu = 0.069, held indenter) snapped from there,
        landing by the left end at tol 1e-6 and by the right at 1e-9."""
        if prob.symmetric:
            return []
        other = other_end(end)
        if (prob.modes[other] != prob.modes[end]           # slipping the same way
                or not self._symmetric_state(prob, u)):
            return []
        return [other] if abs(self._rate(prob, u, t, f"dx_{other}")) <= 10 * self.tol else []

    def _symmetric_state(self, p, u) -> bool:
        """Whether the full arch p at u is a symmetric scene's mirror-symmetric
        state (to 100 tol, scaled), whatever its ends' modes and up to a rigid slide
        (the load point's abscissa is not compared): on the full arch a symmetric
        scene's ends reach their friction limits together under a free indenter,
        one slips first by round-off, and the arch slides with it."""
        if (p.symmetric or not getattr(p, "symmetric_scene", False)
                or any(len(getattr(p, g, ())) == 1
                       for g in ("rolling_ends", "pressed_ends", "lying_ends"))):
            return False
        w = np.asarray(u, dtype=float) / p.scale
        shape = np.delete(p._antisymmetric(w), 3)        # all but the load point's x
        return bool(np.max(np.abs(shape)) <= max(1e-6, 100 * self.tol))

    @staticmethod
    def _no_horizontal_hold(p) -> str:
        """Why a free indenter with both ends slipping has no path ('' otherwise,
        and where a rod's contact stuck on the substrate holds the arch sideways)."""
        if (p is None or p.symmetric or getattr(p, "indenter", "") != "free"
                or getattr(p, "gauged", False)
                or not all(slip_sign(p.modes[e]) for e in p.ends)
                or any(p.contact_mode(c) == "stuck" for c in getattr(p, "substrate_contacts", ()))):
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
        for end in getattr(prob, "substrate_contacts", ()):    # a held rod's contact too
            if slip_sign(prob.contact_mode(end)):
                prob = prob.with_contact_modes(
                    {end: "stuck"}, {end: obs[f"slide_substrate_{end}"]})
                self._event("substrate_stick", prob, u, end=end, reason=reason)
        return prob

    def _segment(self, prob, u, d, target):
        """Load from u toward target; returns the problem and point where it ended."""
        last = t_keep = None
        switches = []       # the arclength protocol's stick/slip switches (_stick_slip_cycle)
        while True:
            back = self._past_waypoint(prob, u, d, target)
            if back is not None:
                return prob, back
            prob, t, stable = self._settle(prob, u, d, t=t_keep, last=last)
            last = t_keep = None
            if not stable and self.jumps:
                prob, u = self._snap_or_fallback(prob, u, t, d)
                if self.status is not None:
                    return prob, u
                continue
            other = "P" if prob.control == "displacement" else "dy"
            # The engine disarms an event within 100 tol of zero at its start, as
            # one the start was located on; the branch point's determinant, of no
            # scale of its own, within 100 tol of arclength of its root
            # (Event.scale_free). The run's own start was located on none: a sway
            # there within that margin (a deep arch on soft springs, 177.6 deg,
            # k = 0.12, at dy = 2.5e-4) is one to see
            first = len(self.points) == 1 and not self.events
            eng = self._engine(prob, u, t, [
                Event("waypoint", lambda v, tt: d * (target - v[-1]), -1),
                # a rate's size is the path's, not a margin's: where the restart
                # lies on its root (a limit point, a step off a sway's branch
                # point) it starts with the sign ahead, as a determinant does. In
                # raw units a 126.8 deg hinged arch's P maximum, 1e-3 in dy past
                # its sway's branch point and 6e-6 above it in P, went unseen at
                # tol 1e-6: its rate never left the 100 tol margin before it
                Event("limit_point", lambda v, tt: self._rate(prob, v, tt, other), 0,
                      scale_free=True),
            ] + self._end_events(prob) + self._force_cap(prob),
                armed=(("branch_point",) if first else ())
                + (("limit_point",) if self._rate_sign_kept() else ()))
            self._slope_at_start(prob, u, eng.point.tangent)
            while True:
                if self.steps >= MAX_STEPS:
                    self.status = -3
                    self.message = TERMINATION_MESSAGES[-3] + self._going_round()
                    return prob, u
                before = eng.point
                t_before = before.tangent
                try:
                    st = eng.step()
                except ContinuationError as exc:
                    if self._back_at_branch(prob, before.u, t_before):
                        # a sidesway branch stalled at its branch point: at a tight
                        # tol Newton fails near it (J singular). The sway has ended
                        back = self._rejoin_symmetric(prob, before.u, d, t_before)
                        if back is not None:
                            prob, u, t_keep = back
                            if self.status is not None:
                                return prob, u
                            break
                    if not (self.fallback and prob.method == "shooting"
                            and hasattr(prob, "as_collocation")
                            and not any(self._ends_in(prob, g)
                                        for g in ("rolling", "pressed"))):
                        raise
                    # solver.method = "auto": collocation takes over where the
                    # shooting corrector stalls (large forces: ill-conditioned IVP)
                    try:
                        prob = prob.as_collocation(u)
                    except ValueError as why:
                        # a geometry with no collocation form (a rod held on the
                        # substrate, a held tip, a rolled spring end): the stall stands
                        raise ContinuationError(
                            f"{exc}; solver.method = 'auto' cannot hand it to collocation "
                            f"there: {why}.", exc.problem, exc.u) from None
                    self._event("method_switch", prob, u, to=prob.method_used)
                    break
                self.steps += 1
                u = st.point.u
                self._record(prob, u, info={"newton_iters": st.point.newton_iters,
                                            **st.point.info}, t=st.point.tangent)
                if self.progress:
                    self.progress(float(u[-1]), len(self.points))
                ev = st.event
                self._located = self._bracket(prob, st)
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
                if ev in PATH_EVENTS and st.also:
                    # an end's own transition at the same point goes first: the
                    # modes or the geometry change there, and whether the path
                    # folds or branches on is the new model's to say (located
                    # first by round-off, a branch point hid a friction limit)
                    ev = next((a for a in st.also if a not in PATH_EVENTS), ev)
                kind, _, end = ev.partition(":")
                if kind == "waypoint":
                    return prob, self._onto_waypoint(prob, u, target, st.point.tangent)
                if kind in PATH_EVENTS:
                    kind, end = self._rod_ends_here(prob, u, kind, end)
                    kind, end = self._limit_at_branch_point(prob, u, t_before, kind, end)
                kind = self._limit_or_lift(kind, prob, u, st.point.tangent, end)
                if kind in ("slip_out", "slip_in"):
                    if self._at_waypoint(prob, u, target):
                        # unloaded to rest, the cone shrinks to a point and round-off
                        # crosses its edge: the waypoint is reached, not a friction limit
                        return prob, u
                    prob = self._depart(prob, u, end, kind)
                    if self._stick_slip_cycle(switches, prob, u):
                        return prob, u
                    last = end
                    t_keep = None if self.jumps else st.point.tangent
                    break
                if kind == "slip_to_stick":
                    for e in [end] + self._mirror_reverses(prob, u, st.point.tangent, end):
                        prob = prob.with_modes({e: "stuck"}, {e: prob.observe(u)[f"dx_{e}"]})
                        self._event("slip_to_stick", prob, u, end=e,
                                    reason="slip velocity reversed")
                    if self._stick_slip_cycle(switches, prob, u):
                        return prob, u
                    t_keep = None if self.jumps else st.point.tangent
                    break
                moved = self._contact_transition(kind, end, prob, u, d)
                if moved is not None:          # rolling, unrolling, touching, separating
                    prob, u, t_keep, stopped = moved
                    if stopped:
                        return prob, u
                    if kind in ("unpress", "unroll", "substrate_contact") and t_keep is None:
                        # a sway with one hinge pressed (one end rolled) back at the
                        # symmetric state where the other touches: on along the
                        # symmetric branch the loading's way, whichever transition
                        # was located first
                        # (where the sway turns back, a snap: its landing, no tangent)
                        prob, u, t_keep = self._ends_symmetric(prob, u, None, d)
                        if self.status is not None:
                            return prob, u
                    if self._transition_cycle(kind, end, prob, u):
                        folded = self._contact_fold(prob, u, d)
                        if folded is None:
                            return prob, u
                        prob, u, t_keep = folded
                        if self.status is not None:
                            return prob, u
                    elif (t_keep is None and not self.jumps
                          and st.point.tangent[-1] * d < 0):
                        # the arclength protocol follows the curve, not the control:
                        # past a fold it moves against the loading, and the new
                        # geometry's branch goes on into that geometry, the way the
                        # curve was going. Oriented by the loading, it would turn
                        # back at once into the old geometry and retrace the curve.
                        t_keep = self._entering(prob, u, -d)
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
                    for e in self._lifting(prob, u, st.point.tangent, end):
                        self._event("lift_off", prob, u, end=e)
                    self.status = 1
                    self.message = TERMINATION_MESSAGES[1] + v
                    return prob, u
                if kind == "max_force":
                    self._event("max_force", prob, u, max_force=self.max_force)
                    self.status = 4
                    return prob, u
                if kind in PATH_EVENTS:
                    # a sidesway branch followed back to its branch point folds there
                    # in the control as its bordered determinant changes sign, and
                    # the other load is stationary there too (the branch is even in
                    # the sway's amplitude): whichever is located first, the sway
                    # has ended. (Left to the fold or the determinant, a 6.7 deg
                    # arch's step from its limit point there went on down the
                    # symmetric branch, where neither changes sign, at tol 1e-6)
                    back = self._rejoin_symmetric(prob, u, d, t_before)
                    if back is not None:
                        prob, u, t_keep = back
                        if self.status is not None:
                            return prob, u
                        break
                    if kind != "branch_point" and self._fold_at_branch_point(prob, u):
                        kind = "branch_point"
                if kind == "limit_point":
                    if not self._at_sway_vertex(prob, u, t_before):
                        self._event("limit_point", prob, u,
                                    of="P" if prob.control == "displacement" else "dy")
                    continue
                if kind == "fold":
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
                    at = prob.observe(u)
                    prob, u, t_new, lead = self._branch(prob, u, t_before, d)
                    if self.status is not None:
                        return prob, u
                    if t_new is None:          # stayed on the symmetric branch
                        # carry on with the same engine; on the full arch along the
                        # tangent from before: at the branch point itself two branches
                        # cross and the null vector of J is not the symmetric branch's
                        eng.point = st.point if prob.symmetric else \
                            replace(st.point, tangent=t_before)
                        continue
                    t_keep, last = t_new, lead
                    if lead is not None:
                        break       # an end stuck in the sway: the friction rules go on
                    if t_new[-1] * d < 0 and self.jumps:   # subcritical: the branch turns back
                        t_keep = None
                        # the branch point's own state: where the snap leaves from
                        prob, u = self._snap(prob, u, t_new, d, cause="branch point",
                                             lam_star=at["dy" if prob.control
                                                         == "displacement" else "P"],
                                             origin=at)
                        if self.status is not None:
                            return prob, u
                    break

    def _fold_at_branch_point(self, prob, u) -> bool:
        """Whether a fold or a limit point of an asymmetric scene's path lies on a
        branch point, J's kernel two-dimensional to tol: the branch arrived on folds at a
        pitchfork's vertex, where the control's rate, the force's and the
        bordered determinant vanish together, and which is located first is
        the tol's. It is the branch point (``_branch``): a 165.3 deg hinged arch
        off centre, under a free indenter, met fold, limit point and branch
        point there at tol 1e-7 (and at 1e-9 with SkylakeX or Prescott BLAS
        kernels), and the branch point alone at 1e-6."""
        return (not prob.symmetric and hasattr(prob, "bifurcation_mode")
                and kernel_is_two(prob, u, self.tol))

    @staticmethod
    def _bracket(prob, st):
        """A located event's bracket where the engine could not close it to tol
        (StepResult.within: the corrector fails between its ends, as it does
        next to a branch point of the full arch at a tight tol), in the run's
        units, for the event recorded at the located point: its dy and P lie
        within these ranges, not within tol."""
        if st.within is None:
            return None
        w = st.within
        a, b = prob.observe(w.a.u), prob.observe(w.b.u)     # b: the located point itself
        within = {"dy": sorted([a["dy"], b["dy"]]), "P": sorted([a["P"], b["P"]]),
                  "scaled_arclength": w.width}
        if w.secant is not None:
            # the root on the secant of the event's function: a second-order estimate
            within["secant"] = {k: a[k] + w.secant * (b[k] - a[k]) for k in ("dy", "P")}
        return {"at": (b["dy"], b["P"]), "within": within}

    def _stick_slip_cycle(self, switches, prob, u) -> bool:
        """Under the arclength protocol: whether this stick/slip switch enters a mode
        set at a state where one of the leg's ``switches`` (kept here, with the
        index of its event) entered it before, as a snap's search tells its own
        cycles (``_passed``). Where a slip's velocity reverses and, stuck,
        the end's margin falls (both to second order), neither the stuck nor the
        slipping branch goes on either way, and the rules would switch round a
        few points 1e-7 apart until MAX_STEPS (a 102.6 deg arch, free indenter:
        2000 rounds). The run stops there (status -5), saying so; the quasi-static
        protocol's snap search ends the same way (-2)."""
        if self.jumps:
            return False
        key = self._switch_key(prob, u)
        k = self._passed(key, [s for s, _ in switches])
        if k is not None:
            one = [e for e in self.events[switches[k][1]:-1]
                   if e["kind"] in ("stick_to_slip", "slip_to_stick")]
            ends = sorted({e["end"] for e in one})
            who = " and ".join(ends_named(e) for e in ends) or "an end"
            names = " -> ".join(f"{e['kind']} ({e['end']})" for e in one)
            obs = prob.observe(u)
            self.status = -5
            self.message = (f"{TERMINATION_MESSAGES[-5]} The stick/slip rules cycle at "
                            f"dy = {obs['dy']:.6g}, P = {obs['P']:.6g}, each round meeting "
                            f"{names}: at its friction limit, {who} would move backwards "
                            "if it slipped and leave its cone if it stuck, so the "
                            "equilibrium curve has no way on that obeys friction.")
            return True
        switches.append((key, len(self.events) - 1))
        return False

    @staticmethod
    def _load_point_low(exc) -> str:
        """Where a stall's last point has the load point within LOW_LOAD_POINT of
        the substrate, how high it stands: the push there goes almost straight
        into the substrate, and the stalls of that family (a force-controlled
        push whose P asks more than the arch carries before its load point comes
        down) stall where round-off has them ('' otherwise; the half arch, whose
        load point is on its axis, is not measured)."""
        p, u = getattr(exc, "problem", None), getattr(exc, "u", None)
        if p is None or u is None or p.symmetric:
            return ""
        try:
            obs = p.observe(u)
        except (ValueError, FloatingPointError):     # said as it is, not lost in a traceback
            return ""
        # each foot's z is the load point's height above it (full_arch.py)
        up = getattr(p, "lifted_end", None)
        heights = [obs[z] for end, z in (("right", "z_R"), ("left", "z_L"))
                   if end != up and z in obs]
        h = min(heights, default=np.inf)
        if not 0 <= h <= LOW_LOAD_POINT:
            return ""
        return (f" There the load point stands {h:.2g} above the substrate (dy = "
                f"{obs['dy']:.6g}, P = {obs['P']:.6g}): the push goes almost straight into it.")

    @staticmethod
    def _on_search(exc) -> str:
        """Where a stop was met off the path, on a jump's way (snap_search.py)."""
        search = getattr(exc, "on_search", None)
        if search is None:
            return ""
        return (f" It was met on the search for the landing of the snap from control "
                f"{search[0]:.6g}, at dy = {search[1]:.6g} on its unstable branch.")

    @staticmethod
    def _at_waypoint(prob, u, target) -> bool:
        return abs(u[-1] - target) <= 1e-6 * prob.lam_scale

    def _onto_waypoint(self, prob, u, target, t):
        """The state at the waypoint's control itself, in place of the located
        point's row (t: the path's tangent there, to orient the row's). The
        engine locates a waypoint as any event, to tol of scaled arclength, so
        its control can be off the waypoint by that much: a spring arch pushed
        from rest to dy = 0.00233 ended 4.9e-8 short, where its stiffness of 130
        moved P by 6.4e-6 (21 tol). One solve at fixed control puts it there (to
        round-off on shooting, to solve_bvp's boundary tol on collocation).
        Where that fails, or lands further than 100 tol from the located point (a
        fold at the waypoint), the located point stays."""
        if u[-1] == target:
            return u
        out = correct_at_control(prob, u, target, self.tol)
        if out is None or np.max(np.abs((out[0] - u) / prob.scale)) > 100 * self.tol:
            return u
        w = out[0]
        self.points.pop()                # the located point's row
        self._record(prob, w, info={"newton_iters": out[1], **out[2]}, t=tangent(prob, w, t))
        return w
