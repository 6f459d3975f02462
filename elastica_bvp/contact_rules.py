"""The contact rules of a loading run: rolling, pressed and lying ends, lift-off,
which contact an event is, and dead ends.

A mixin of ``protocol.Driver``. Each transition restarts the continuation from
the located event point in another model or geometry, named after what it
turns into what (COCO's "one segment per mode"):

* tip -> rolling (``rolling_contact``): the end's tangent reaches the substrate;
* rolling -> tip (``unroll``): the contact rolls back to the tip;
* touching -> tip on the axis (``unroll``, at_axis): released, the contact
  rolls back to the tips while they still touch;
* hinge -> pressed (``end_pressed``): a pinned end's tangent reaches the
  substrate, which then holds it there with a reaction moment;
* pressed -> hinge (``end_released``): that moment returns to zero;
* pressed -> lying (``lying_contact``): the rod beside the pressed hinge comes
  down onto the substrate and lies on it;
* lying -> pressed (``lying_released``): the flat part shrinks back to the hinge;
* on the substrate -> lifted (``lift_off``, followed): an end's f_y returns to 0
  under a held indenter, and the arch goes on on one foot (``_lift``);
* lifted -> on the substrate (``touch_down``): the lifted tip comes down again,
  and stands (stuck) where it lands.

Touching tips (the rolled tails meeting on the axis, a tip held on the other
end's tail or arm, the spring tails' tips) have their rules in
tip_contact_rules.py, and an arm's rod held on the substrate in
rod_contact_rules.py; ``_contact_transition`` hands each event to them.

A transition that repeats one made at the same point is a dead end (no
geometry's path leads on); the run stops with status -5 (``_transition_cycle``),
unless the two geometries join there as a fold's halves do (a hinge's release
and press, a contact's unroll and roll; ``_contact_fold``), and the arch snaps
(under the arclength protocol, the curve goes on through the fold instead).

See half_arch.py, ends_touching.py, tip_on_tail.py and tip_on_arm.py for the
mechanics of each geometry.
"""
from __future__ import annotations

import math

import numpy as np

from .elastica.ends_touching import HalfArchEndsTouching
from .elastica.full_arch import FullArch
from .elastica.rod_on_substrate import FullArchRodOnSubstrate
from .elastica.spring_tail import FullArchSpringTipsTouching
from .elastica.spring_tip_on_arm import FullArchSpringTipOnArm
from .elastica.supports import other_end
from .elastica.tip_on_arm import FullArchTipOnArm
from .elastica.tip_on_tail import FullArchTipOnTail
from . import snap_search
from .branch_rules import MIRROR_KEY
from .numerics.continuation import Event, tangent
from .status import DEAD_END

# the end geometries two ends enter or leave together at a symmetric state
# (_ends_symmetric): the switch, the event entering, the event leaving
PAIRED = {"pressed": ("switch_pressed", "end_pressed", "end_released"),
          "rolling": ("switch_rolling", "rolling_contact", "unroll")}

# _entering: a margin's change across its probe (2e-6 along the tangent) at most this
# is round-off (margins are O(1) angles and lengths, shot to ~1e-13), not a rate
ROUND_OFF_CHANGE = 1e-12

# a path's release of both hinges (unroll of both contacts) at their symmetric state
# onto a branch unstable to sidesway goes on along the sway (_sway_at_release);
# False: the old rule, down that branch (kept for the tests of the stops it led to)
SWAY_AT_RELEASE = True

def describe_contact(kind, prob, where) -> str:
    """One sentence: which points of the arch meet what, in the scene's units."""
    at = f"(x = {where['x']:.4g}, y = {where['y']:.4g})"
    if kind == "substrate_contact":
        s = where["s"]
        if abs(s - getattr(prob, "s_e", 0.0)) <= 1e-12:
            return f"The indented point reaches the substrate {at}."
        pm = "+-" if prob.symmetric else ""
        s_txt = f"s = {pm}{abs(s) if pm else s:.4g}"
        end = "right" if prob.symmetric or s > 0 else "left"
        if end in ContactRules._ends_in(prob, "lying") and abs(s) < 1.0:
            return (f"The rod lying beside the hinge ({s_txt}) would peel off the substrate "
                    f"{at}: its contact force there returns to zero.")
        if abs(abs(s) - 1.0) <= 1e-12:
            if end in ContactRules._ends_in(prob, "pressed"):
                # kappa_end -> 0 at a pressed hinge (half_arch.py)
                return (f"Beside the pressed hinge ({s_txt}) the rod comes down onto the "
                        f"substrate {at}: it would lie along it.")
            return (f"The tangent at the end ({s_txt}) comes down to the substrate {at}: the "
                    "rod beside the end would touch it.")
        return f"The arch touches the substrate at {s_txt} {at}."
    if prob.symmetric:      # the half arch meets its mirror image on the axis
        return f"The arch touches itself at s = +-{where['s']:.4g} {at}."
    s_l, s_r = where["s"]
    return f"The arch touches itself: s = {s_l:.4g} meets s = {s_r:.4g} {at}."


# The cycles of transitions at one point that can be a fold: the end geometry the
# cycle leaves and enters, and the fold's place as its event names it.
FOLD_CYCLES = {frozenset({"end_released", "end_pressed"}): ("pressed", "pressed hinge's release"),
               frozenset({"unroll", "rolling_contact"}): ("rolling", "contact's unroll")}


class ContactRules:
    """Needs from the host: ``tol``, ``status``, ``message``, ``events``, ``_event``,
    ``stop_message`` (the status-2 message), and from the friction rules
    ``_settle``, ``_rate``, ``_mode_sets`` and ``_record_changes``."""

    _transitions = ()    # recent transitions: (kind, end, scaled point, events after it)
    _cycle = ()          # the last cycle of transitions found: (kind, end) each

    # -- which ends do what ------------------------------------------------------------
    @staticmethod
    def _slips(prob):
        """The slip directions a stuck end can start: a tip on the axis only outward."""
        return ("slip_out",) if getattr(prob, "at_axis", False) else ("slip_out", "slip_in")

    @staticmethod
    def _ends_in(prob, geometry):
        """The ends in an end geometry ("rolling", "pressed", "lying"): the half
        arch's one end by its flag, the full arch's by its set ``<geometry>_ends``."""
        if prob.symmetric:
            return ("right",) if getattr(prob, geometry, False) else ()
        return tuple(e for e in prob.ends if e in getattr(prob, f"{geometry}_ends", ()))

    def _rolling_ends(self, prob):
        return self._ends_in(prob, "rolling")

    def _contact_events(self, prob):
        ev = []
        lying = self._ends_in(prob, "lying")
        for end in self._ends_in(prob, "pressed"):
            if end in lying:
                # the flat part shrinks back to the hinge: pressed again
                ev.append(Event(f"unlie:{end}", lambda u, t, e=end: prob.lie_margin(u, e), -1))
                continue
            # the reaction moment returns to zero: the hinge turns freely again
            ev.append(Event(f"unpress:{end}", lambda u, t, e=end: prob.press_margin(u, e), -1))
        for end in self._rolling_ends(prob):
            # the contact has rolled back to the tip: the end lifts its tail again
            ev.append(Event(f"unroll:{end}", lambda u, t, e=end: prob.unroll_margin(u, e), -1))
        if isinstance(prob, HalfArchEndsTouching):
            # the tips stop pushing on each other
            ev.append(Event("separate:right", lambda u, t: u[4], -1))
        if isinstance(prob, FullArchSpringTipsTouching):
            # the spring tails' tips stop pushing on each other
            ev.append(Event("tips_push:right", lambda u, t: prob.push(u), -1))
        if isinstance(prob, FullArchTipOnTail):
            # the held tip's push, the contact point's room on the tail, its angle
            for name in prob.MARGINS:
                ev.append(Event(f"held_{name}:{prob.toucher}",
                                lambda u, t, k=name: prob.contact_margins(u)[k], -1))
        ev += self._rod_events(prob)
        up = getattr(prob, "lifted_end", None)
        if up is not None:
            # the lifted tip comes down to the substrate again
            ev.append(Event(f"touch_down:{up}", lambda u, t, e=up: prob.observe(u)[f"lift_{e}"],
                            -1))
        return ev

    def _lift(self, prob, u, end, lam_sign):
        """At an end's lift-off (f_y = 0): (problem, point, tangent) on one foot, the
        tangent oriented so that the tip rises (``_entering``), with the event
        recorded; or (None, why not, None) where the model does not go on."""
        up = getattr(prob, "lifted_end", None)
        if up is not None:
            n = sum(prob.supports[e].kind == "spring" for e in prob.ends)
            held = f"pulled sideways by its spring{'s' if n > 1 else ''}" if n else "stress-free"
            return None, (" Its other end is lifted already: the arch hangs from the "
                          f"{prob.indenter} indenter, {held}, and the model follows it no "
                          "further."), None
        # the half arch has no one-foot geometry: its two ends lift together, at P = 0
        why = getattr(prob, "why_not_lift", lambda e: "The model does not follow an end "
                      "off the substrate.")(end)
        if prob.observe(u)["P"] <= 100 * self.tol * prob.f:
            # no load (the start of a push, or its end, or both ends of a symmetric
            # arch at once): a foot slipping or free carries no force off its cone's
            # line, and at zero force the arch can turn about the indenter as a rigid
            # body, which fixes nothing
            beyond = self._beyond_the_feet(prob, u)
            if beyond:          # the push lifts an end as it begins: say why
                return None, " " + beyond + " " + (why or (
                    "At no load the arch on one foot could turn about the held indenter "
                    "as a rigid body, its foot sliding with no force: the model does not "
                    "start a push on one foot.")), None
            return None, (" There is no load on the arch (P = 0): nothing holds it on "
                          "the substrate, and it could turn about the indenter as a rigid "
                          "body, stress-free."), None
        if why is not None:
            return None, " " + why, None
        lifted, v = prob.switch_lifted(u, end)
        t = self._entering(lifted, v, lam_sign)
        self._event("lift_off", lifted, v, end=end, followed=True)
        return lifted, v, t

    def _lifting(self, prob, u, t, end) -> list:
        """The ends that leave the substrate where a run or search stops at ``end``'s
        lift-off, going along t: ``end``, and on the full arch the other end too
        where it lifts at the same point (``_lifts_here``). With no load on the
        arch, its f_y = P - f_y(end) is zero there too: where the load falls to
        zero both feet leave together (the half arch's one end stands for both;
        the full arch had named the end located first), but as a push begins with
        the load point beyond a foot, that foot's f_y rises and it stays."""
        other = other_end(end)
        both = not prob.symmetric and self._lifts_here(prob, u, t, other)
        return [end, other] if both else [end]

    @staticmethod
    def _beyond_the_feet(prob, u) -> str:
        """Where the load point lies beyond a foot, as a sentence: the first push then
        turns the arch about that foot and lifts the other end at once."""
        o = prob.observe(u)
        if "x_p" not in o:
            return ""
        feet = {"right": prob.x0 + o["dx_right"], "left": -(prob.x0 + o["dx_left"])}
        for foot, other, side in (("right", "left", 1.0), ("left", "right", -1.0)):
            if side * (o["x_p"] - feet[foot]) > 0:
                return (f"The load point (x = {o['x_p']:.4g}) lies beyond the {foot} foot "
                        f"(x = {feet[foot]:.4g}): the push turns the arch about that foot "
                        f"and lifts the {other} end at once.")
        return ""

    def _tip_lands(self, prob, u):
        """The end whose tip itself meets the substrate (theta_end = pi), if it can
        roll; None for the other contacts, which stop the run."""
        if not hasattr(prob, "can_roll") or getattr(prob, "at_axis", False):
            return None
        obs = prob.observe(u)
        return self._nearest(obs, [e for e in prob.ends if e not in self._rolling_ends(prob)
                                   and prob.can_roll(e) and self._tip_down(obs, e)])

    @staticmethod
    def _nearest(obs, ends, distance=lambda obs, e: abs(math.sin(obs[f"theta_end_{e}"]))):
        """Of the ends within the margin of a transition, the one nearest its own
        root, by ``distance(obs, end)`` (by default the tip's tangent from the
        substrate's): the event located there is that end's (a substrate contact's
        gap is one function of the whole arch, and names no end). Taken in the
        ends' order, a 178.2 deg hinged arch at e/R = 0.0009 had its left hinge
        pressed at tol 1e-6 where its right one's event was located, 6.5e-6 in dy
        before its own press (each end presses at its own point off centre)."""
        return min(ends, key=lambda e: distance(obs, e), default=None)

    def _tip_down(self, obs, end) -> bool:
        """Whether an end's tangent at its tip is on the substrate (theta_end = pi,
        or 0), to 100 tol: where a tip lands and rolls."""
        return abs(math.sin(obs[f"theta_end_{end}"])) <= max(1e-6, 100 * self.tol)

    def _end_presses(self, prob, u):
        """The hinged end whose tangent itself comes down to the substrate, turned
        inward (theta_end = pi), if the model can press it; else None."""
        if not hasattr(prob, "can_press"):
            return None
        obs = prob.observe(u)
        return self._nearest(obs, [e for e in prob.ends if e not in self._ends_in(prob, "pressed")
                                   and prob.can_press(e) and self._comes_down(obs, e)])

    def _comes_down(self, obs, end) -> bool:
        """Whether an end's tangent is down on the substrate, turned inward
        (theta_end = pi), to 100 tol."""
        th = obs[f"theta_end_{end}"]
        return abs(math.sin(th)) <= max(1e-6, 100 * self.tol) and math.cos(th) < 0

    def _ends_symmetric(self, prob, u, t, toward, search=False):
        """At an end's contact transition, on a path or a snap's search: where the
        other end is at the same transition's state (both hinges at theta = pi
        with no moment, or both tips down with their contact at the tip), the
        state mirror-symmetric, a sway on the one end's geometry has come back to
        the symmetric branch, as at a sway's branch point; which of the two
        transitions is located first is round-off's choice. The path or search
        goes on along the symmetric branch the way ``toward`` (the loading's, or
        toward the control a search left): both ends in the geometry (pressed, or
        rolled: the branch that goes deeper) or both out of it, whichever's
        branch goes that way (``snap_search.ONTO_SYMMETRIC``). Where that is the
        branch out of the geometry (hinges released, contacts unrolled) and it is
        unstable to sidesway, the path or search goes on along the sway instead,
        or a path snaps where the sway turns back (``_sway_at_release``; a
        ``search`` does not). Returns the problem, point and tangent to go on
        from: as given where the state is not that one, or neither goes that way;
        a snap's landing with no tangent (the status set if it found none)."""
        if not snap_search.ONTO_SYMMETRIC:
            return prob, u, t
        if prob.symmetric:
            # the half arch's ends move together: a release (an unroll) is the
            # symmetric state's
            geometry = "pressed" if prob.can_press() else "rolling"
            sway = (self._sway_at_release(prob, u, toward, geometry, search)
                    if not self._ends_in(prob, geometry) else None)
            return sway or (prob, u, t)
        if not getattr(prob, "symmetric_scene", False):
            return prob, u, t
        eps = max(1e-6, 100 * self.tol)
        obs = prob.observe(u)
        if abs(obs["x_p"]) > eps * prob.a:        # not the mirror-symmetric state
            return prob, u, t
        for geometry, (switch, into, out) in PAIRED.items():
            if all(self._at_switch(prob, u, obs, geometry, end, eps) for end in prob.ends):
                break
        else:
            return prob, u, t
        inside = f"{geometry}_ends"
        last = self._just_made(obs, (into, out))
        just = bool(last)
        arrived = False
        for enter in (True, False):
            p, v, switched = prob, u, []
            for end in prob.ends:
                if (end in getattr(p, inside)) != enter:
                    p, v = getattr(p, switch)(v, end)
                    switched.append(end)
            if (just and len(switched) == 1
                    and last.get("end") == self._end_label(p, switched[0])):
                # undoing only the transition just made is the branch it arrived on,
                # reversed: where the path or search came along the symmetric branch
                # (both rolled, both pressed) and both ends reach the switch together,
                # it goes on through, the other end switched too. A search goes on so
                # whichever way the control then moves, as through any transition: it
                # had gone back and retraced itself to its start (-2, a 155.1 deg
                # spring arch under force control, its tips reached together). So
                # does a path under the arclength protocol, which follows the curve,
                # not the control: with one end switched alone at the pair's fold,
                # the other's slip reversed and stuck, the modes parted, and the
                # transitions went round (-5; a 164.3 deg friction arch, mu = 0.30,
                # where the half arch folds)
                arrived = True
                continue
            tp = self._entering(p, v, toward if t is None or not search else np.sign(t[-1]))
            if tp[-1] * toward > 0 or (arrived and (search or not self.jumps)):
                if not enter:
                    sway = self._sway_at_release(p, v, toward, geometry, search)
                    if sway is not None:
                        return sway
                if not switched:
                    return prob, u, t          # on as it was: both ends switched already
                for end in switched:
                    if just and last.get("end") == self._end_label(p, end):
                        self.events.remove(last)        # the transition just made, undone
                    else:
                        self._event(into if enter else out, p, v, end=end)
                return p, v, tp
        return prob, u, t

    def _just_made(self, obs, kinds) -> dict:
        """The last event where it is one of ``kinds`` made at this state (dy to
        100 tol): the transition that brought the run here; else {}."""
        last = self.events[-1] if self.events else {}
        made_here = abs(last.get("dy", np.inf) - obs["dy"]) <= max(1e-6, 100 * self.tol)
        return last if last.get("kind") in kinds and made_here else {}

    def _at_switch(self, prob, u, obs, geometry, end, eps) -> bool:
        """Whether an end is at the state where it enters or leaves ``geometry``
        (PAIRED): in it, at its margin; out of it, able to enter and at the
        entry (a hinge's or a tip's tangent down on the substrate)."""
        if end in getattr(prob, "lying_ends", ()):
            return False
        if geometry == "pressed":
            if not hasattr(prob, "press_margin"):
                return False
            return (abs(prob.press_margin(u, end)) <= eps * prob.phi
                    if end in prob.pressed_ends
                    else prob.can_press(end) and self._comes_down(obs, end))
        if not hasattr(prob, "unroll_margin") or end in getattr(prob, "pressed_ends", ()):
            return False
        return (abs(prob.unroll_margin(u, end)) <= eps if end in prob.rolling_ends
                else prob.can_roll(end) and self._tip_down(obs, end))

    def _sway_at_release(self, prob, u, toward, geometry, search=False):
        """At the ends' symmetric state, on a path going ``toward`` with both ends
        just out of ``geometry`` (PAIRED: both hinges released, both contacts
        unrolled; prob, u: a half arch, or the full arch with neither end in it):
        where that symmetric branch is unstable to sidesway
        (``HalfArch.sway_stable``), the path goes on along the sway that keeps
        one end in the geometry, the branch that meets the symmetric state there.

        Along one geometry the antisymmetric determinant's sign change is a
        ``branch_point``; across a change of geometry its sign starts afresh, and
        a release onto a stretch a push left at its branch point for the sway
        would follow that unstable stretch down to the branch point (a silent
        wrong answer, and then a snap that comes back to where it began). It is
        a branch point too, of the piecewise-smooth kind: recorded there (with
        ``at`` "hinges" or "tips"), and followed unless ``follow = "symmetric"``.

        Where neither one-sided sway goes ``toward`` (both turn back from the
        state), the state is a dead end of the quasi-static path: as at a
        subcritical branch point, the arch snaps, searched along the sway
        (``snap_search``); returned is the landing, with no tangent (the path
        settles there afresh). A snap's own search (``search``) goes on instead:
        it does not land on such a state (``_inadmissible``).

        Returns (problem, point, tangent) on the sway, or None: the branch is
        stable, or its stability has no reference, or it stays."""
        if not SWAY_AT_RELEASE or not self._sway_unstable(prob, u):
            return None
        switch, into, out = PAIRED[geometry]
        at = {"pressed": "hinges", "rolling": "tips"}[geometry]
        obs = prob.observe(u)
        if self.follow == "symmetric":
            self._event("branch_point", prob, u, symmetry="antisymmetric",
                        followed="symmetric", at=at)
            return None
        full, v = FullArch.from_half(prob, u) if prob.symmetric else (prob, u)
        ways = []
        for end in full.ends:
            p, w = getattr(full, switch)(v, end)
            tp = self._entering(p, w, toward)
            other = next(e for e in full.ends if e != end)
            ways.append((p, w, tp, other))
        onward = [way for way in ways if way[2][-1] * toward > 0]
        if not onward and (search or self._transitions_here(prob, u)):
            # a search goes on (it lands on no such state); and where the ends'
            # transitions have gone back and forth at this point already, the
            # point is a fold of the path at the contacts, which the cycle's rule
            # finds (_contact_fold): a 140.4 deg spring arch under force control,
            # its tips reached together at a fold, rolled and unrolled there at
            # tol 1e-6 and snapped from a spurious branch point instead
            return None
        ways = onward or ways
        # the two are mirror images: the one whose load point moves toward +x, as
        # at a branch point (a held indenter's does not move: the right end kept)
        key = [tp[6] for _, _, tp, _ in ways]
        pick = (int(np.argmax(key)) if max(abs(k) for k in key) > MIRROR_KEY
                else next((i for i, way in enumerate(ways) if way[3] == "left"), 0))
        p, w, tp, left_out = ways[pick]
        last = self._just_made(obs, (into, out))
        if last:
            self.events.remove(last)        # the symmetric transition, not taken
        self._event("branch_point", prob, u, symmetry="antisymmetric",
                    followed="bifurcating", at=at, **({} if onward else {"subcritical": True}))
        self._event(out, p, w, end=left_out)
        if prob.symmetric:
            self.models_used.append("FullArch")
        if onward or not self.jumps:
            return p, w, tp
        # both sways turn back: the arch snaps along the one taken (its landing
        # is the path's next state; a failed search has set the status)
        p, w = self._snap(p, w, tp, toward, cause="branch point", lam_star=obs["lam"],
                          origin=obs)
        return p, w, None

    def _end_lies(self, prob, u):
        """The pressed end whose neighbouring rod comes down onto the substrate
        (kappa_end = 0), if any."""
        obs = prob.observe(u)
        lying = self._ends_in(prob, "lying")
        return self._nearest(obs, [e for e in self._ends_in(prob, "pressed") if e not in lying
                                   and abs(obs[f"kappa_end_{e}"]) <= max(1e-6, 100 * self.tol)],
                             distance=lambda obs, e: abs(obs[f"kappa_end_{e}"]))

    def _contact_stop(self, kind, prob, u, why="", **extra):
        """Stop at a contact the model does not follow, saying where it is. The
        run's other contact, where its gap is within 100 tol of zero there too,
        is met at the same point: it is recorded and said beside it (which of
        two gaps that close together is located first is round-off's: a 149.7 deg
        arch's tips meet on the axis as their tangents come down to the
        substrate, 2e-10 apart in dy)."""
        own = kind.split("_")[0]
        where = prob.contact_where(u, own)
        gaps = prob.contact_gaps(u)
        self._event(kind, prob, u, gaps=gaps, where=where, **extra)
        said = describe_contact(kind, prob, where)
        for other in self.contacts:
            if other != own and abs(gaps.get(other, np.inf)) <= 100 * self.tol:
                at = prob.contact_where(u, other)
                # (the first contact's own fields, a hold's ``followed`` or ``ends``,
                # are not this one's)
                self._event(f"{other}_contact", prob, u, gaps=gaps, where=at)
                also = describe_contact(f"{other}_contact", prob, at)
                said += f" At the same point {also[0].lower()}{also[1:]}"
        self.status = 2
        self.message = f"{self.stop_message} {said}{why}"

    def _ends_event(self, kind, prob, u, which, **extra):
        """An event of one end, or of a symmetric full arch's two at once (``"end":
        "both"``, as the half arch's events name them; its forces the right end's)."""
        ev = self._event(kind, prob, u, end=which[0] if len(which) == 1 else None, **extra)
        if len(which) > 1:
            ev["end"] = "both"
        return ev

    # -- the transitions ---------------------------------------------------------------
    @staticmethod
    def _same_point(w, w0) -> bool:
        """Two scaled states of the same model at one point, to 1e-6: where a
        transition was made before (a cycle's repeat)."""
        return len(w0) == len(w) and np.linalg.norm(w - w0) <= 1e-6 * (1.0 + np.linalg.norm(w))

    def _transitions_here(self, prob, u) -> bool:
        """Whether a contact transition was made at this point already."""
        w = np.asarray(u, dtype=float) / prob.scale
        return any(self._same_point(w, w0) for _, _, w0, _ in self._transitions)

    def _transition_cycle(self, kind, end, prob, u) -> bool:
        """Whether this contact transition repeats one made at the same point.

        Where neither of two geometries that meet at a point goes on with the
        loading (an end's contact rolls back to its tip while the tip's own path
        would land again at once), the transitions would go back and forth
        without end. The run stops (status -5), with the cycle's first round of
        events kept and the repeat taken back, unless the cycle is a fold of the
        path (``_contact_fold``), from which the arch snaps.
        """
        if not end and self.events:
            end = self.events[-1].get("end", "")     # a landing names its end in its event
        # named by the event the transition recorded (a landing may roll, press or lie)
        label = self.events[-1]["kind"] if self.events else kind
        w = np.asarray(u, dtype=float) / prob.scale
        for k, (kind0, end0, w0, _) in enumerate(self._transitions):
            if (kind0, end0) == (label, end) and self._same_point(w, w0):
                del self.events[self._transitions[-1][3]:]     # this repeat's own events
                self._cycle = [(k0, e0) for k0, e0, _, _ in self._transitions[k:]]
                cycle = [k0 + (f" ({e0})" if e0 else "")
                         for k0, e0, _, _ in self._transitions[k:]]
                self.status = -5
                self.message = (f"{DEAD_END} At dy = {prob.observe(u)['dy']:.6g} "
                                f"the events {' -> '.join(cycle)} repeat: each geometry's own "
                                "path leads straight back to the other, and the jump that "
                                "follows is not modelled.")
                return True
        self._transitions = list(self._transitions[-7:]) + [(label, end, w, len(self.events))]
        return False

    def _geometry_key(self, prob) -> tuple:
        """The ends' contact geometries, and the modes of rods held on the
        substrate, to tell states of one point apart."""
        return ((type(prob).__name__,) + tuple(self._ends_in(prob, g)
                                               for g in ("rolling", "pressed", "lying"))
                + (tuple(sorted(getattr(prob, "contact_modes", {}).items())),))

    def _margins(self, prob):
        """The functions that must stay >= 0 in prob's contact geometry: its ends'
        release margins and the gaps the scene checks."""
        out = [ev.fn for ev in self._contact_events(prob)]
        out += [lambda u, t, k=kind: prob.contact_gaps(u)[k] for kind in self.contacts]
        return out

    def _entering(self, prob, u, lam_sign):
        """The unit tangent (scaled) at u of prob's branch, oriented into prob's
        geometry: a snap's search that meets a contact transition goes on along the
        new geometry's branch in the direction in which the margins that vanish at
        the switch grow, whichever way the control then moves (at a fold of the
        geometries, the unstable branch turns back). Where no margin decides, the
        control keeps its direction.

        A margin is read first by where it is violated a probe's length to either
        side, and where that is no answer (it stays clear on both), by which way it
        grows, if it is within 100 tol of zero here (a margin of the switch). The
        state an end's switch is located at is off the switch by the location's
        error, and the probe's change in a margin can be smaller than that: two
        spring tips reaching the substrate together (173.4 deg, k = 7.9), paired
        1e-7 in dy short of their switch at tol 1e-6, had their margins at 3.7e-7,
        clear on both sides of a 1e-6 probe, and the tips' branch was taken on the
        way the control went, along which the margins fall."""
        e = np.zeros(len(u))
        e[-1] = lam_sign
        t = tangent(prob, u, e / prob.scale)
        h = 1e-6
        fns = self._margins(prob)
        # each margin once at each probe: the count and the growth read the same values
        ahead = np.array([fn(u + h * t * prob.scale, t) for fn in fns])
        behind = np.array([fn(u - h * t * prob.scale, t) for fn in fns])
        n_ahead, n_behind = int(np.sum(ahead < 0.0)), int(np.sum(behind < 0.0))
        if n_ahead != n_behind:
            return -t if n_behind < n_ahead else t
        eps = max(1e-6, 100 * self.tol)
        grows = 0
        for fn, change in zip(fns, ahead - behind):
            # a change at round-off (a branch tangent to the margin's zero) says
            # nothing either way
            if abs(fn(u, t)) <= eps and abs(change) > ROUND_OFF_CHANGE:
                grows += np.sign(change)
        return -t if grows < 0 else t

    def _contact_fold(self, prob, u, d):
        """At a cycle of two transitions of one end at one point (``_transition_cycle``):
        whether it is a fold of the path, and if so its snap. (problem, point,
        tangent) or None: the point the snap landed on (tangent None), or under the
        arclength protocol the fold itself, with the released branch's tangent.

        A hinge's release and press (``end_released``, ``end_pressed``): there the
        hinge is at theta = pi with no moment, and both geometries meet. Pressed,
        the moment would pull as the loading goes on (kappa_end passes phi);
        released, the hinge would turn below the substrate (theta_end passes pi).

        A rolled contact's return to its tip (``unroll``, ``rolling_contact``): the
        contact is at the tip and the tangent there on the substrate, and both
        geometries meet. Rolling, the contact would pass the tip as the loading goes
        on (the loaded length outgrows the rod); at its tip, the end would turn
        below the substrate (theta_end passes pi).

        Both are then admissible on the other side, with the loading undone: the
        two branches join there, as the two halves of a fold in the control do,
        and the released (tip) branch is the continuation past it, if along it the
        end turns back above the substrate. Under displacement control the arch
        snaps: the landing is searched along that branch, as from a fold
        (``_snap``). On a symmetric full arch both ends may fold at once, their
        transitions taken one end at a time: the cycle is then the pair's, and
        both are released."""
        kinds = frozenset(k for k, _ in self._cycle)
        # a landing's event names the half arch's end "both" and its unroll
        # "right": one end (a 159.5 deg arch's cycle, read as two, raised on
        # the half arch's missing mirror test)
        def named(e):
            return prob.ends if e == "both" else (e,)
        ends = sorted({x for _, e in self._cycle for x in named(e)})
        if kinds not in FOLD_CYCLES or not ends:
            return None
        geometry, at = FOLD_CYCLES[kinds]
        released, v = prob, u
        for end in ends:
            if end in self._ends_in(released, geometry):
                released, v = getattr(released, f"switch_{geometry}")(v, end)
        if len(ends) > 1 and not released.is_mirror_symmetric(v, max(1e-6, 100 * self.tol)):
            return None
        ks = [(0 if end == "right" else 3) for end in ends]

        def lifts(t):
            # the ends turn back above the substrate (theta_end falls below pi)
            return all(t[k] * released.scale[k] < 0 for k in ks)

        # the released branch with the loading undone, the end lifting, in the
        # friction modes that obey the law along it, the fewest changed; else in
        # the modes as they are (no mode set does: the jump's route then cannot
        # obey friction, as the fold and the snap report)
        back = [(len(changes), n, p, t, changes)
                for n, (p, t, changes) in enumerate(self._mode_sets(released, v, d))
                if t[-1] * d < 0 and lifts(t)]
        if back:
            *_, released, t, changes = min(back, key=lambda b: b[:2])
        else:
            e_lam = np.eye(len(v))[-1]
            t, changes = tangent(released, v, e_lam * d / released.scale), {}
            t = -t if t[-1] * d > 0 else t
            if not lifts(t):
                return None     # no fold: the end would go on below the substrate
        self.status = self.message = None
        # the cycle's first round (released and entered again, at this point) was no
        # transition: the path folds here
        here = prob.observe(u)["dy"]
        while (self.events and self.events[-1]["kind"] in kinds
               and set(named(self.events[-1].get("end"))) <= set(ends)
               and abs(self.events[-1]["dy"] - here) <= 1e-6 * prob.a):
            self.events.pop()
        self._ends_event("fold", released, v, ends, at=at, obeys_friction=bool(back))
        self._record_changes(released, v, changes, "fold")
        if not self.jumps:
            # the arclength protocol follows the curve through the fold: on along the
            # released branch, the loading undone
            return released, v, t
        return (*self._snap(released, v, t, d, cause="fold"), None)

    def _contact_transition(self, kind, end, prob, u, d, during_snap=False):
        """The transition an event calls for: (problem, point, tangent or None,
        stopped) to restart from, or None when the event is not one of these.
        ``during_snap``: met on a snap's search, which enters the new geometry
        along its own branch (``_entering``) and stops itself where none goes on."""
        if isinstance(prob, FullArchTipOnTail):
            return self._held_transition(kind, end, prob, u, d)
        if isinstance(prob, FullArchSpringTipsTouching):
            return self._spring_tips_transition(kind, end, prob, u, d)
        if kind == "substrate_contact":
            # an end's own contact: its tip lands and rolls, a hinge is pressed, or the
            # rod beside a pressed hinge lies down. Ends that meet it at the same point
            # (a symmetric full arch) switch together, before any mode is chosen. In
            # a scene of no mirror symmetry they meet it at points of their own,
            # however close: the other end's event locates its own, a first step
            # away (an angle margin of 100 tol put a 177.5 deg arch's right hinge
            # down 1.5e-5 in dy early, 2.3e-3 in P, at e/R = -0.0016 and tol 1e-6)
            paired = prob.symmetric or getattr(prob, "symmetric_scene", False)
            for found, switch, event in ((self._tip_lands, "switch_rolling", "rolling_contact"),
                                         (self._end_presses, "switch_pressed", "end_pressed"),
                                         (self._end_lies, "switch_lying", "lying_contact")):
                which = found(prob, u)
                if which:
                    while which:
                        before, at = prob, u
                        prob, u = getattr(prob, switch)(u, which)
                        # where the full arch takes over from the half (a spring end
                        # rolls), the event is the half arch's: both ends
                        self._event(event, *((before, at) if before.symmetric
                                             and not prob.symmetric else (prob, u)), end=which)
                        which = found(prob, u) if paired else None
                    return prob, u, None, False
            held = self._hold_rod(prob, u, d, during_snap)
            if held is not None:
                return held
        if isinstance(prob, FullArchRodOnSubstrate) and kind.startswith("rod_"):
            return self._rod_transition(kind, end, prob, u, d, during_snap)
        releases = {"unpress": ("switch_pressed", "end_released"),
                    "unlie": ("switch_lying", "lying_released")}
        if kind in releases:
            switch, event = releases[kind]
            prob, u = getattr(prob, switch)(u, end)
            self._event(event, prob, u, end=end)
            return prob, u, None, False
        if kind == "touch_down":
            prob, u = prob.switch_lifted(u, end)
            self._event("touch_down", prob, u, end=end)
            return prob, u, None, False
        if (kind == "self_contact" and isinstance(prob, HalfArchEndsTouching)
                and prob.unroll_margin(u) <= 100 * self.tol):
            # the touching tips' rolled contact back at the tips: there the loaded rod
            # reaches the axis at the tips' own contact, so the self gap closes with
            # the unroll margin, and either event may be located first; it is the unroll
            kind = "unroll"
        if kind == "unroll":
            if isinstance(prob, HalfArchEndsTouching):
                prob, u = prob.to_tip_at_axis(u)
                self._event("unroll", prob, u, end="right", at_axis=True)
                return prob, u, None, False
            prob, u = prob.switch_rolling(u, end)
            self._event("unroll", prob, u, end=end)
            return prob, u, None, False
        if kind == "self_contact" and not prob.symmetric:
            where = prob.contact_where(u, "self")
            # a state just before the touch: back along the loading tangent
            t_back = tangent(prob, u, np.eye(len(u))[-1] * d / prob.scale)
            before = u - 1e-4 * t_back * prob.scale
            tips = FullArchSpringTipsTouching.start(prob, u, where)
            if tips is not None:
                return self._spring_tips_meet(prob, u, *tips, d)
            started = (FullArchTipOnTail.start(prob, u, where, before)
                       or FullArchTipOnArm.start(prob, u, where, before)
                       or FullArchSpringTipOnArm.start(prob, u, where, before))
            if started is not None:
                touch, v = started
                n_events = len(self.events)
                self._event("self_contact", prob, u, gaps=prob.contact_gaps(u), where=where,
                            ends=touch.TOUCH, end=touch.toucher, followed=False,
                            released=True)
                onset = self._touch_or_release(prob, u, touch, v, d)
                if onset is not None and onset[3]:
                    # released: the tip grazes the tail and moves off it; held: the
                    # push grows with the loading, and the hold is followed
                    p, w, t, _, held = onset
                    if held:
                        self.events[n_events].update(followed=True, released=False)
                    return p, w, t, False
                del self.events[n_events:]      # the stop records the contact afresh
                if onset is None:
                    why = ("no quasi-static path goes on: held there the contact would have "
                           "to pull, and released the tip would cross it, in every mode set "
                           "the friction law allows (the arch would jump)")
                else:
                    why = ("no quasi-static path goes on: a snap would be due, which is not "
                           "followed from a contact")
                self._contact_stop("self_contact", prob, u, f" The {touch.toucher} tip meets "
                                   f"{touch.contact_name}, and {why}.",
                                   ends=touch.TOUCH, end=touch.toucher, followed=False)
                return prob, u, None, True
            self._contact_stop("self_contact", prob, u, " " + self._touch_not_held(prob, u, where))
            return prob, u, None, True
        if kind == "self_contact" and self._tips_meet_as_they_roll(prob, u):
            return self._roll_and_touch(prob, u)
        if kind == "self_contact" and self._tips_meet(prob, u):
            return self._touching(prob, u, prob.contact_gaps(u))
        if kind == "separate":
            rolled, v = prob.to_rolling(u)
            rolled, t_roll, _ = self._settle(rolled, v, d)
            if self._tails_would_overlap(rolled, v, t_roll):
                onto = self._onto_tail(prob, u, d)
                if onto is not None:
                    return (*onto, False)
                self._overlap_stop(prob, u, " No mode set the friction law allows holds "
                                   "one tip on the other's tail with the loading either.")
                return prob, u, None, True
            self._event("ends_separate", rolled, v, end="right")
            return rolled, v, t_roll, False
        return None
