"""The snap's search: the jump at fixed control to the next admissible equilibrium.

A mixin of ``protocol.Driver``. From a fold, an unstable slip or a subcritical
branch point, the search follows the continued (unstable) branch by
pseudo-arclength until it crosses the control it left with an admissible
state, the landing. On the way it applies the friction rules (an end may start
or stop slipping) and the contact transitions (a hinge pressed or let go, a tip
rolling, an end lifting on one foot), and it says why where it finds no
landing (status -2). Where an end at its limit can neither slip along a branch
nor stick at the jump's start, it slides at the fixed control instead (``_slide``);
so does the one slipping end of an unstable slip whose searches find no landing
(``_slide_instead``).
The stretch it followed is kept apart (``unstable``): it is never reported as an
equilibrium path.
"""
from __future__ import annotations

import numpy as np

from .elastica.supports import slip_sign
from .elastica.tip_on_tail import FullArchTipOnTail
from .numerics.continuation import (ContinuationError, Event, Point, StepResult, newton,
                                    newton_at_control, tangent)
from .status import MAX_STEPS, TERMINATION_MESSAGES, ends_named

# the events of an end's own contact that change its geometry (contact_rules.py), and
# what the transitions record
GEOMETRY_SWITCHES = ("unpress", "unlie", "unroll", "substrate_contact", "touch_down")
GEOMETRY_EVENTS = ("end_pressed", "end_released", "lying_contact", "lying_released",
                   "rolling_contact", "unroll", "lift_off", "touch_down", "self_contact",
                   "ends_separate")
# An unstable slip of one end (displacement control, shooting) is searched along
# the branches first, and slid at fixed dy where they lead to no landing. True
# slides first: a second route to the same landing, which the tests compare.
SLIDE_FIRST = False
MAX_SNAP_LENGTH = 50.0  # scaled arclength allowed to find a snap's landing
SAME_STATE = 100        # tol: states this close (scaled) on a search are one
# What a search compares to tell its own start (or the start's mirror image) from
# a landing, and each one's image in the mirror (name, sign)
MIRRORED = {"dy": ("dy", 1.0), "P": ("P", 1.0), "x_p": ("x_p", -1.0), "Q": ("Q", -1.0),
            **{f"{q}_{a}": (f"{q}_{b}", 1.0) for q in ("fx", "fy", "dx")
               for a, b in (("left", "right"), ("right", "left"))}}
# A search back at a sway's branch point goes on along the symmetric branch there,
# and so does a search or a path whose sway on one pressed hinge (or one rolled
# end) comes back to the state where both hinges touch (both tips come down).
# False: the rules before (on through the point into the sway's mirror image), for
# the tests that show where those led.
ONTO_SYMMETRIC = True


class SnapSearch:
    """Needs from the host: ``tol``, ``status``, ``message``, ``events``,
    ``unstable``, ``steps``, ``stop_at_snap``, ``_event``, ``_record``,
    ``_engine``, ``_end_events``, ``_end_label``, ``_no_horizontal_hold``; from
    the friction rules ``_oriented``, ``_others_stick``,
    ``_path_obeys_friction``, ``_friction_offence``, ``_end_forces``, ``_rate`` and
    ``_fallback``; from the contact rules ``_contact_transition``, ``_entering``,
    ``_lift``, ``_lifting``, ``_contact_stop``, ``_overlap_stop``, ``_margins``,
    ``_geometry_key``, ``_tips_meet``, ``_tails_would_overlap`` and
    ``_ends_symmetric``; from the branch rules ``_back_at_branch``,
    ``_rejoin_symmetric`` and ``_sway_unstable``."""

    def _snap(self, prob, u, t, d, cause, lam_star=None, route=None, origin=None):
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

        ``origin``: the observation of the point the snap leaves from, where u is
        a step off it (a branch point, u on its sway): a search that comes back
        there, or to its mirror image, has found no landing (``_back_at_start``).
        """
        if isinstance(prob, FullArchTipOnTail):
            # a jump from a held contact is not searched: the search has no rules for
            # the hold's margins (a search never enters a hold: it stops at the
            # overlap of touching tails and at any touch of the full arch's arms)
            self._held_stop(prob, u, f"a snap would be due ({cause})")
            return prob, u
        n_events, n_unstable = len(self.events), len(self.unstable)
        try:
            prob1, u1, acted = self._jump(prob, u, t, d, cause, lam_star, route, True,
                                          origin)
            if self.status != -2 or not acted:
                return self._stop_says_path(prob1, u1)
            self._rewind(n_events, n_unstable)
            return self._stop_says_path(*self._jump(prob, u, t, d, cause, lam_star, route,
                                                    False, origin)[:2])
        except (np.linalg.LinAlgError, ContinuationError) as exc:
            # a singular tangent (-4) or a stalled corrector (-1) on the way: the run
            # stops (Driver.run), and its message says it was on this search, and
            # where, not only the path's end
            rows = self.unstable[-1] if len(self.unstable) > n_unstable else ()
            exc.on_search = (prob.observe(u)["lam"] if lam_star is None else lam_star,
                             rows[-1]["dy"] if rows else prob.observe(u)["dy"])
            raise

    def _slide(self, prob, u, labels, lam_star, before, cause, route, why):
        """Where an end at its friction limit can neither slip along a branch (it
        would move backwards) nor stick (it would leave its cone), let it slide at
        the fixed dy (``_slide_from``). None (the run stops as before) unless the
        cycle is at the jump's own control lam_star (an equilibrium the jump starts
        from, not a state on its search), one end is in it, under displacement
        control, on shooting.
        """
        obs = prob.observe(u)
        if len(labels) != 1 or not self._can_slide(prob):
            return None
        if abs(obs["lam"] - lam_star) > 100 * self.tol * prob.lam_scale:
            return None
        end = "right" if labels[0] == "both" else labels[0]
        slips = [e.get("direction") for e in self.events if e.get("during") == "snap"
                 and e["kind"] == "stick_to_slip" and e["end"] == labels[0]]
        if end not in prob.ends or not slips or slips[-1] not in ("slip_out", "slip_in"):
            return None
        return self._slide_from(prob, u, end, slips[-1], lam_star, before, cause, route, why)

    def _slide_instead(self, prob, u, route, n_events, n_unstable, failed):
        """An unstable slip whose searches along the branches found no landing (-2):
        the one slipping end slides at the jump's own dy instead (``_slide_from``),
        from the state the jump starts at. Physically that is the jump itself: the
        end's slip is unstable because, at fixed dy, moving it on pushes it further
        out of its cone. Where the slide lands, the failed searches are taken back;
        where it does not, they stand, and their message says how far the slide went.
        Under displacement control, on shooting, with one end slipping only.
        ``failed``: the searches' (problem, point), returned where the slide fails;
        None where the slide goes first (``SLIDE_FIRST``): then a failed slide leaves
        no trace and returns None."""
        slipping = [e for e in prob.ends if slip_sign(prob.modes[e])]
        if len(slipping) != 1 or not self._can_slide(prob):
            return failed
        end = slipping[0]
        saved = (list(self.events), list(self.unstable), self.status, self.message)
        self._rewind(n_events, n_unstable)
        before = prob.observe(u)
        self.unstable.append([])
        self._record(prob, u, branch="unstable")
        why = (f"The searches along the branches from control {before['lam']:.6g} found "
               f"no landing, so {ends_named(self._end_label(prob, end))} slid at that dy "
               "instead." if failed else "")
        slid = self._slide_from(prob, u, end, prob.modes[end], before["lam"], before,
                                "unstable slip", route, why)
        if self.status != -2:
            return slid
        # no landing by the slide either: the searches' record and message stand
        said = self.message[len(TERMINATION_MESSAGES[-2]) + 1:]
        self.events[:], self.unstable[:], self.status, self.message = saved
        if failed is not None:
            self.message += " " + said
        return failed

    @staticmethod
    def _can_slide(prob):
        """A slide holds dy and drives the end's dx: displacement control, and the
        shooting models (``ArchModel.with_slide``)."""
        return prob.control == "displacement" and prob.method == "shooting"

    def _slide_from(self, prob, u, end, slip, lam_star, before, cause, route, why):
        """Let ``end`` slide the way ``slip`` says at the fixed dy lam_star: the arch
        held by the end at each dx (``ArchModel.with_slide``), driven that way,
        until its friction holds it again (the landing, an equilibrium on the cone's
        edge). These states are no equilibria of the free arch: they are the path of
        a slow slide, friction resisting at its limit while the elastic push exceeds
        it. Where the slide meets anything else first, its rows and events are taken
        back and the run stops (-2), saying ``why`` the slide was tried and where it
        ended."""
        obs = prob.observe(u)
        named = ends_named(self._end_label(prob, end))
        sup, dy = prob.supports[end], float(lam_star)   # the jump's control
        held = prob.with_modes({end: slip}).with_slide(end, dy)
        v = np.array(u, dtype=float)
        v[-1] = obs[f"dx_{end}"]
        events = [Event("cone", lambda w, tt: sup.friction_margin(
                      self._end_forces(held.observe(w), end))[slip], 1)]
        # the other ends' events, and its own slip_to_stick: the slide turning back
        events += [e for e in self._end_events(held) if not e.name.startswith("branch")]
        e_dx = np.zeros(len(v))
        e_dx[-1] = slip_sign(slip)
        n_events, n_rows = len(self.events), len(self.unstable[-1])
        self._event("slide", held, v, end=end, during="snap", direction=slip)
        eng = self._engine(held, v, e_dx / held.scale, events)
        length = 0.0
        while length < MAX_SNAP_LENGTH and self.steps < MAX_STEPS:
            st = self._search_step(eng, held, slide=True)
            length += st.arclength
            w = st.point.u
            if st.event is None:
                continue
            kind = st.event.partition(":")[0]
            if kind == "cone":
                land = prob.with_modes({end: "stuck"}, {end: held.observe(w)[f"dx_{end}"]})
                x = np.array(w, dtype=float)
                x[-1] = dy
                hint = np.zeros(len(x))
                hint[-1] = 1.0
                # polished at dy itself: the slide held dy to its corrector's tol only
                polished = newton(land, x, hint, self.tol)
                if polished is not None:
                    x = polished[0]
                if self._back_at_start(land.observe(x), obs):
                    # friction holds the end where the slide starts: it did not move,
                    # and a "landing" there is no jump (a 166.6 deg arch's right end,
                    # on its cone's edge at P = 1.03, "slid" 5e-16 twice at tol 1e-9,
                    # each a snap event with no drop)
                    return self._slide_failed(prob, u, n_events, n_rows, (
                        f"{why} Slid at that dy, {named} is held by friction where it "
                        "starts: the slide does not move it."))
                t = tangent(land, x, hint / land.scale)
                bad = self._inadmissible(land, x, t)
                if bad:
                    return self._slide_failed(prob, u, n_events, n_rows, (
                        f"{why} Slid at that dy, {named} reached the cone again "
                        f"where no landing can be: {bad}."))
                pt = Point(x, t, st.point.newton_iters, st.point.residual, st.point.info)
                return land, self._landed(land, x, StepResult(pt), before, cause,
                                          route="slide at fixed dy" + (f", {route}" if route
                                                                       else ""))
            return self._slide_failed(prob, u, n_events, n_rows, (
                f"{why} Slid at that dy, {named} driven {slip.replace('_', ' ')} met "
                f"'{st.event}' at dx = {held.observe(w)[f'dx_{end}']:.6g} before "
                "friction held it again."))
        return self._slide_failed(prob, u, n_events, n_rows, (
            f"{why} Slid at that dy, {named} went on without friction holding it again."))

    def _search_step(self, eng, prob, **info):
        """One step of a search, counted and recorded on its unstable stretch."""
        st = eng.step()
        self.steps += 1
        self._located = self._bracket(prob, st)     # for an event recorded at its point
        self._record(prob, st.point.u, branch="unstable", t=st.point.tangent,
                     info={"newton_iters": st.point.newton_iters, **st.point.info, **info})
        return st

    def _slide_failed(self, prob, u, n_events, n_rows, message):
        """Stop (-2) where a slide found no landing: its rows and events are taken
        back, so the record ends where the jump had no route on."""
        del self.events[n_events:]
        del self.unstable[-1][n_rows:]
        self._no_landing(message)
        return prob, u

    def _stop_says_path(self, prob, u):
        """A search that stops the run without a landing (a contact, no landing):
        where its path broke the friction law on the way, as a landing's snap
        event says by path_obeys_friction, its message and its last event say so."""
        if self.status in (None, 3) or not self.unstable:
            return prob, u
        offence = self._friction_offence(self.unstable[-1], prob)
        if offence is not None:
            end, dy, what = offence
            self.message += (f" On the search's path the {self._end_label(prob, end)} end "
                             f"{what} from dy = {dy:.6g}: the path to this stop does not "
                             "obey friction everywhere, and statics does not fix it.")
            if self.events and self.events[-1].get("during") == "snap":
                self.events[-1]["path_obeys_friction"] = False
        return prob, u

    def _rewind(self, n_events, n_unstable):
        """Take back a jump search that found no landing: its events, its unstable
        stretch and its stop."""
        del self.events[n_events:]
        del self.unstable[n_unstable:]
        self.status = self.message = None

    def _jump(self, prob, u, t, d, cause, lam_star, route, strict, origin):
        """One search for the snap's landing (see ``_snap``): (problem, point,
        whether the strict rule stuck an end on the way)."""
        acted = False
        before = prob.observe(u)
        origin = before if origin is None else origin
        lam_star = before["lam"] if lam_star is None else lam_star
        start = np.array(u, dtype=float)
        self.unstable.append([])
        # the branch from where the snap starts, and the slope it leaves with
        self._record(prob, u, branch="unstable", t=t)
        length = 0.0
        switched_at = []        # (modes and geometry, point) of every switch on the way
        rejected = []           # the crossings of the control that were no landing
        while True:
            key = self._switch_key(prob, u)
            # the same state to 100 tol: a switch's point is located to tol, and
            # where modes cycle at one point each round lands a little off the last
            # (8e-6 in P at tol 1e-6, none at 1e-9: the cycle went unseen at the one)
            passed = self._passed(key, switched_at) is not None
            if passed and self.events and self.events[-1]["kind"] in (
                    GEOMETRY_EVENTS):
                # a state passed before, in the same geometry: the branches the search
                # followed through the contact transitions close in a loop
                self._no_landing(f"The search from control {lam_star:.6g} came back, through "
                                 "contact transitions, to a state it had passed (dy = "
                                 f"{prob.observe(u)['dy']:.6g}): the branches it follows "
                                 "close in a loop without a landing.")
                return prob, u, acted
            if passed:
                # the stick/slip rules cycle at one point (an end on its cone's edge,
                # at rest): the jump has no way on along a branch; one end alone may
                # still slide at the fixed control (_slide)
                ends = sorted({e["end"] for e in self.events[-2:] if e.get("during") == "snap"
                               and e["kind"] in ("stick_to_slip", "slip_to_stick")})
                who = " and ".join(ends_named(e) for e in ends) or "an end"
                why = (f"The stick/slip rules cycle at dy = {prob.observe(u)['dy']:.6g} "
                       f"during the jump from control {lam_star:.6g}: at its friction "
                       f"limit, {who} would move backwards if it slipped and leave its "
                       "cone if it stuck, so statics gives the jump no route on.")
                slid = self._slide(prob, u, ends, lam_star, before, cause, route, why)
                if slid is not None:
                    return slid[0], slid[1], acted
                self._no_landing(why)
                return prob, u, acted
            switched_at.append(key)
            events = [Event("landing", lambda v, tt: d * (v[-1] - lam_star), 0)]
            events += [e for e in self._end_events(prob)
                       if not e.name.startswith("branch")]
            if getattr(prob, "indenter", None) == "free" and prob.control == "displacement":
                # a frictionless point contact cannot pull: beyond P = 0 the arch would
                # leave the indenter, and no state on is a landing
                events.append(Event("indenter_lift_off", lambda v, tt: prob.observe(v)["P"], -1))
            # The landing event is disarmed at the search's own start (there it is
            # zero); a switch's point elsewhere was located on another event and
            # can lie within 100 tol of the control short of it: disarmed there, a
            # 176.7 deg hinged arch's landing 2.2e-5 in P past a hinge's press
            # (force control, tol 1e-6) went unseen. Still disarmed where the
            # restart is the snap's start again, or its mirror image (_back_at_start)
            at_start = (self._back_at_start(prob.observe(u), origin)
                        or len(u) == len(start)
                        and self._same_state(u / prob.scale, start / prob.scale))
            eng = self._engine(prob, u, t, events, armed=() if at_start else ("landing",))
            switched = False
            while length < MAX_SNAP_LENGTH and self.steps < MAX_STEPS:
                t_prev = eng.point.tangent
                st = self._search_step(eng, prob)
                length += st.arclength
                v = st.point.u
                kind, _, end = (st.event or "").partition(":")
                if kind == "fold" and ONTO_SYMMETRIC and self._back_at_branch(prob, v, t_prev):
                    # the continued branch is a sway, back at a branch point of the
                    # symmetric branch: the search goes on along that, toward the
                    # control it left. Through the point the sway goes on into its
                    # own mirror image, and round to the mirror of the fold the
                    # snap left from: the same P, a landing with no drop
                    toward = 1 if lam_star > v[-1] else -1
                    prob, u, t = self._rejoin_symmetric(prob, v, toward, t_prev,
                                                        during="snap")
                    if t is None:
                        return prob, u, acted
                    switched = True
                    crossed = self._crossed_stepping_off(prob, u, t, lam_star, toward, d)
                    if crossed is not None:
                        out = self._crossing(prob, crossed.u, crossed, lam_star, before,
                                             origin, cause, route, rejected)
                        if out is not None:
                            return (*out, acted)
                    break
                if kind == "landing" and st.point.tangent[-1] * d > 0:
                    out = self._crossing(prob, v, st.point, lam_star, before, origin, cause,
                                         route, rejected)
                    if out is None:
                        continue
                    return (*out, acted)
                kind = self._limit_or_lift(kind, prob, v, st.point.tangent, end)
                if kind in ("slip_out", "slip_in"):
                    prob = self._depart(prob, v, end, kind, during="snap")
                    if self._no_horizontal_hold(prob):
                        # every end slips under a free indenter: no regular path in
                        # these modes, and whether the solver's tangent exists at all
                        # is round-off's (one BLAS kernel raised where another gave
                        # a rigid slide's direction). The others stick if that path
                        # obeys friction; else the rigid slide below, said there
                        p1, t, why = (self._others_hold(prob, v, st.point.tangent, end,
                                                        slip_sign(kind)) if strict
                                      else (prob, None, ""))
                    else:
                        t = self._oriented(prob, v, st.point.tangent, end, slip_sign(kind))
                        p1, t = (self._others_stick(prob, v, t, end, slip_sign(kind))
                                 if strict else (prob, t))
                        why = ""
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
                                        + why + rigid)
                        return prob, v, acted
                    u, switched = v, True
                    break
                if kind == "slip_to_stick":
                    for e in [end] + self._mirror_reverses(prob, v, st.point.tangent, end):
                        prob = prob.with_modes({e: "stuck"}, {e: prob.observe(v)[f"dx_{e}"]})
                        self._event("slip_to_stick", prob, v, end=e, during="snap",
                                    reason="slip velocity reversed")
                    t = tangent(prob, v, st.point.tangent)
                    u, switched = v, True
                    break
                if kind.startswith("rod_"):
                    # a rod held on the substrate: released, its contact slipping or
                    # sticking on the way; or its contact point at an end of its
                    # span, which stops the search
                    n_ev = len(self.events)
                    moved = self._contact_transition(kind, end, prob, v, d, during_snap=True)
                    for e in self.events[n_ev:]:
                        e["during"] = "snap"
                    if moved[3]:
                        self.message += (f" The jump from control {lam_star:.6g} reaches it "
                                         "before any landing.")
                        return moved[0], moved[1], acted
                    prob, u = moved[0], moved[1]
                    t = (moved[2] if moved[2] is not None
                         else self._entering(prob, u, st.point.tangent[-1]))
                    switched = True
                    break
                if kind in GEOMETRY_SWITCHES or (kind == "self_contact"
                                                 and self._tips_meet(prob, v)):
                    # an end's own contact changes on the way (a hinge pressed or let go,
                    # the rod beside it lying down or lifting, a tip rolling, the rolled
                    # tails meeting on the axis): the search goes on in the new geometry,
                    # into it
                    n_ev = len(self.events)
                    moved = self._contact_transition(kind, end, prob, v, d, during_snap=True)
                    if moved is not None and not moved[3]:
                        prob, u = moved[0], moved[1]
                        t = self._entering(prob, u, st.point.tangent[-1])
                        if kind in ("unpress", "unroll", "substrate_contact"):
                            prob, u, t = self._ends_symmetric(
                                prob, u, t, 1 if lam_star > v[-1] else -1, search=True)
                        for e in self.events[n_ev:]:
                            e["during"] = "snap"
                        switched = True
                        break
                if kind == "separate":
                    # the touching tips' push returns to zero on the way: the search goes
                    # on with the tails rolling free, unless they would overlap
                    rolled, w = prob.to_rolling(v)
                    t_free = self._entering(rolled, w, st.point.tangent[-1])
                    if self._tails_would_overlap(rolled, w, t_free):
                        self._overlap_stop(prob, v, f" The jump from control {lam_star:.6g} "
                                           "reaches this before any landing.", during="snap")
                        return prob, v, acted
                    self._event("ends_separate", rolled, w, end="right", during="snap")
                    prob, u, t, switched = rolled, w, t_free, True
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
                    lifting = self._lifting(prob, v, st.point.tangent, end)
                    for e in lifting:
                        self._event("lift_off", prob, v, end=e, during="snap")
                    where = ends_named("both" if len(lifting) == 2 else self._end_label(prob, end))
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

    def _crossing(self, prob, v, point, lam_star, before, origin, cause, route, rejected):
        """A crossing of the control at v (``point``: its tangent and Newton's
        count): (problem, point) to end the search with, the landing or a stop
        that says there is none; None where it is no landing (rejected, said in
        ``rejected``) and the search goes on."""
        why = self._inadmissible(prob, v, point.tangent)
        if why:
            self._event("landing_rejected", prob, v, reason=why)
            rejected.append(f"dy = {prob.observe(v)['dy']:.6g}: {why}")
            return None
        if self._back_at_start(prob.observe(v), origin):
            # the branches it followed lead back to the state the snap left, or its
            # mirror image: no landing (it is why the arch snaps)
            self._no_landing(f"The search from control {lam_star:.6g} came back to the "
                             "state the snap started from (or its mirror image): the "
                             "branches it follows lead to no other landing.")
            return prob, v
        return prob, self._landed(prob, v, StepResult(point, "landing"), before, cause,
                                  route)

    def _crossed_stepping_off(self, prob, u, t, lam_star, toward, d):
        """Where a search's step off a branch point onto the symmetric branch went
        past the control it seeks (u, t: the step's point and tangent; the branch
        point lay short of it, ``toward`` it): the crossing in between, on the
        symmetric branch, found by Newton at that control from u (the branch is
        regular there), as a Point; None where the step stayed short, the crossing
        goes against the snap's direction d (no landing), or Newton fails (the
        search goes on from u, past it). The step is a fixed scaled offset
        (``BRANCH_OFFSETS``), and a small snap's landing can lie within it: a
        167 deg hinged arch's, 0.0046 below a branch point in P, against a step of
        0.0075 (force control); the search then ran on and found none."""
        if (u[-1] - lam_star) * toward < 0 or t[-1] * d <= 0:
            return None
        out = newton_at_control(prob, u, lam_star, self.tol)
        if out is None:
            return None
        v = out[0]
        G = prob.residual_jacobian(v)[0]
        return Point(v, tangent(prob, v, t), out[1],
                     float(np.max(np.abs(G / prob.residual_scale))))

    def _switch_key(self, prob, u):
        """A switch's state: its mode set, its geometry and its scaled point."""
        return (tuple(sorted(prob.modes.items())), self._geometry_key(prob),
                np.asarray(u, dtype=float) / prob.scale)

    def _passed(self, key, keys):
        """The index of the first of ``keys`` (``_switch_key``s) at the state of
        ``key``: the same modes and geometry, the point to SAME_STATE tol; or None."""
        return next((i for i, k in enumerate(keys)
                     if k[:2] == key[:2] and self._same_state(k[2], key[2])), None)

    def _same_state(self, w, w0) -> bool:
        """Two scaled states of one model the same to SAME_STATE tol: a state a
        search passed before, or its own start."""
        return len(w) == len(w0) and np.max(np.abs(w - w0)) <= SAME_STATE * self.tol

    def _back_at_start(self, obs, origin) -> bool:
        """Whether a crossing of the control (its observation ``obs``) is the state
        the snap started from (``origin``), or its mirror image: no jump. Each of
        the load, the load point's place and reaction, and each end's forces and
        displacement, to SAME_STATE tol (of its size where that is above 1). The
        other load coordinate alone does not tell: a small snap's landing, one end
        rolled, lay 4e-5 in dy from its start (a 170.7 deg arch on springs, force
        control), and another 3.6e-3 in P (a 148.0 deg hinged release, P = 43),
        within that margin at tol 1e-6."""
        keys = [k for k, (m, _) in MIRRORED.items() if k in origin and m in obs]
        near = SAME_STATE * self.tol

        def same(image):
            return all(abs(image[k][1] * obs[image[k][0]] - origin[k])
                       <= near * max(1.0, abs(origin[k])) for k in keys)
        return same({k: (k, 1.0) for k in keys}) or same(MIRRORED)

    def _no_landing(self, why):
        """Stop the run: a snap found no landing (-2), and why."""
        self.status = -2
        self.message = f"{TERMINATION_MESSAGES[-2]} {why}"

    def _snap_or_fallback(self, prob, u, t, d):
        """A snap from an unstable slip along the route ``_settle`` chose; if it finds
        no landing and the one-end-at-a-time rules had another route, along that;
        if neither lands, a slide at fixed dy (``_slide_instead``)."""
        fallback, n_unstable, n_start = self._fallback, len(self.unstable), len(self.events)
        u0, prob0 = u, prob
        route = "joint" if fallback else "sequential"
        if SLIDE_FIRST:
            slid = self._slide_instead(prob, u, route, n_start, n_unstable, None)
            if slid is not None:
                return slid
        prob, u = self._snap(prob, u0, t, d, cause="unstable slip", route=route)
        if self.status == -2 and fallback is not None:
            first = self.message
            n_start, (prob0, t, _) = fallback
            self._rewind(n_start, n_unstable)
            route = "sequential, the joint route found no landing"
            prob, u = self._snap(prob0, u0, t, d, cause="unstable slip", route=route)
            if self.status == -2:
                self.message += f" (The joint friction rule's route: {first})"
        if self.status != -2 or SLIDE_FIRST:
            return prob, u
        return self._slide_instead(prob0, u0, route, n_start, n_unstable, (prob, u))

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
        if self.follow != "symmetric" and self._sway_unstable(prob, u):
            # the search does not follow branch points: past an odd number of them
            # the symmetric branch it crosses the control on is unstable to sidesway
            # (a scene that follows the symmetric branch asks for it all the same)
            return "the symmetric state is unstable to sidesway"
        return ""
