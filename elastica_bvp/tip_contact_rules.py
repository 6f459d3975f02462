"""The contact rules of touching tips: the half arch's rolled tails meeting on
the axis, a tip held on the other end's tail or arm, the spring tails' tips.

A mixin of ``protocol.Driver``, beside ``contact_rules.ContactRules`` (which
decides which contact an event is, and hands these over). The transitions:

* rolling -> touching (``self_contact``, followed): the curled tails meet on the
  axis (``_touching``; at once with the roll: ``_roll_and_touch``);
* touching -> rolling (``ends_separate``): the tips' push returns to zero and
  the free tails move apart (``ContactRules._contact_transition``, which stops
  the run instead where they would overlap: ``_overlap_stop``);
* touching -> a tip on a tail (``self_contact``, "from": "touching tips"): the
  push returns to zero with the free tails overlapping, and the right tip
  slides onto the left tail, held there (``_onto_tail``; the full arch);
* full arch: a touch -> a tip held on the other's tail or arm (``self_contact``,
  followed), where released the tip would cross it and held its push grows
  (``_touch_or_release``); held -> free (``ends_separate``) where the push
  returns to zero; a hold's other margins stop the run (``_held_transition``);
* the spring tails' tips meeting on the axis, pushing on each other while the
  push grows, and separating where it returns to zero (``_spring_tips_meet``,
  ``_spring_tips_transition``).

Where none goes on, the run stops, saying which contact and why.
"""
from __future__ import annotations

from .contact_rules import describe_contact
from .elastica.ends_touching import HalfArchEndsTouching
from .elastica.full_arch import ENDS, FullArch
from .elastica.supports import other_end
from .elastica.tip_on_arm import FullArchTipOnArm
from .elastica.tip_on_tail import IDX, FullArchTipOnTail, arcs_from_load, at_tip
from .friction_rules import RATE_EPS

# At the stop the tips meet at an angle (theta_tip ~ 200 deg on Fig. 2b(ii), not
# the 270 deg at which a contact could slide smoothly onto the tails), so they
# would have to slip past each other.
STOP_AT_TAIL_OVERLAP = ("The tips' contact force returns to zero while the free tails would "
                        "still overlap: one tip would have to slide past the other, onto its "
                        "tail, which breaks the mirror symmetry; the model does not follow.")


# A tip held on the other end's tail or arm (``contact_margins`` of tip_on_tail.py
# and tip_on_arm.py): what ends the hold where each margin reaches zero; "push"
# releases the tip, the rest stop
HELD_MARGINS = {
    "push": "the push returns to zero",
    "tail_tip": "the contact point slides off the tip of the {other} end's tail",
    "tail_contact": ("the contact point slides down the {other} end's tail to where it "
                     "meets the substrate"),
    "angle": "the {toucher} rod behind its tip comes to lie along {met}",
    "arm_end": "the contact point slides down the {other} arm to its end on the substrate",
    "arm_load": "the contact point slides up the {other} arm to the load point",
}


class TipContactRules:
    """Mixin: touching tips. Needs the Driver's ``_event``, ``_settle``,
    ``_mode_sets``, ``_rate``, ``_record_changes``, ``_contact_stop``, ``_tip_lands``,
    ``tol``, ``status``, ``message`` and ``stop_message``."""

    def _tips_meet(self, prob, u) -> bool:
        """A self contact of a rolling half arch at its tail's tip (on the axis)."""
        if (not prob.symmetric or not getattr(prob, "rolling", False)
                or isinstance(prob, HalfArchEndsTouching)):
            return False
        return self._tip_on_axis(prob, u)

    def _tip_on_axis(self, prob, u) -> bool:
        """The half arch's tip (a rolled tail's, if rolled) on the axis, to 100 tol."""
        return abs(prob.tip_x(u)) <= max(1e-6, 100 * self.tol) * prob.a

    def _tips_meet_as_they_roll(self, prob, u) -> bool:
        """A self contact of a symmetric half arch at its standing tip, on the axis,
        just as the tip's tangent comes down to the substrate: frictionless ends
        under a free indenter, which carry no horizontal force, reach the axis
        exactly as their tangent turns horizontal (seen to 1e-16 in x)."""
        if (not prob.symmetric or getattr(prob, "rolling", False) or prob.at_axis
                or isinstance(prob, HalfArchEndsTouching)):
            return False
        return self._tip_on_axis(prob, u) and self._tip_lands(prob, u) == "right"

    def _roll_and_touch(self, prob, u):
        """The tips roll and touch at once: the touching ends (ends_touching.py) from
        their onset, s_c = 1 and N = 0."""
        gaps = prob.contact_gaps(u)
        rolled, v = prob.switch_rolling(u, "right")
        self._event("rolling_contact", rolled, v, end="right")
        return self._touching(rolled, v, gaps)

    def _touching(self, rolled, v, gaps):
        """The rolled tails of the half arch touch on the axis (``gaps`` the contact
        gaps there): the touching ends from their onset, N = 0, followed."""
        touching, w = HalfArchEndsTouching.from_rolling(rolled, v)
        self._event("self_contact", touching, w, gaps=gaps, ends="touch", followed=True)
        return touching, w, None, False

    @staticmethod
    def _tails_would_overlap(rolled, v, t) -> bool:
        """Whether the free tails of the rolling arch at v, moving along its tangent t
        (scaled; as ``_settle`` chose it, a snap's included), would cross the axis: the
        tips' contact force vanishing is then no separation."""
        t = t * rolled.scale
        eps = 1e-6
        return rolled.tip_x(v + eps * t) - rolled.tip_x(v - eps * t) < 0

    def _touch_or_release(self, free, u, touch, v, d):
        """At a tip's touch, the rate problem of friction and contact together.

        Each mode set the friction law allows at the ends (``_mode_sets``) is
        tried twice: with the contact held (the push must grow) and released
        (the tip must move off the tail). Returns (problem, point, tangent,
        stable, held) for the admissible choice that continues the loading with
        the fewest mode changes (else one that can only start against it, a
        snap: stable False), with its mode changes recorded; None if nothing
        obeys both laws.
        """
        found = []
        for held, model, w in ((True, touch, v), (False, free, u)):
            for p, ts, changes in self._mode_sets(model, w, d):
                if held:
                    ok = self._rate(p, w, ts, "N_contact") > RATE_EPS * p.fh
                else:
                    ok = not self._tip_would_cross(p, w, ts)
                if ok:
                    stable = bool(ts[-1] * d > 0)
                    found.append((not stable, len(changes), len(found), p, w, ts, stable, held,
                                  changes))
        if not found:
            return None
        *_, p, w, t, stable, held, changes = min(found, key=lambda f: f[:3])
        self._record_changes(p, w, changes, "contact onset")
        return p, w, t, stable, held

    @staticmethod
    def _tip_would_cross(free, v, t) -> bool:
        """Whether the free full arch at v, just past a located touch of its arms,
        moving along its tangent t (scaled), would bring them further together
        (the tip crossing the tail) instead of apart."""
        t = t * free.scale
        eps = 1e-6
        return free.contact_gaps(v + eps * t)["self"] < free.contact_gaps(v - eps * t)["self"]

    def _onto_tail(self, touching, u, d):
        """Where the touching tips' push returns to zero while the free tails would
        overlap: one tip slides past the other, onto its tail, and is held there
        (FullArchTipOnTail.at_tips). The right tip is taken (the mirror image has the
        left), on the side of the left tail its rod lies on. Each mode set the
        friction law allows is tried; the hold must go on with the loading, its push
        growing and the contact point moving onto the tail. Returns (problem, point,
        tangent) with the event recorded, or None."""
        rolled, v = touching.to_rolling(u)
        full, w = FullArch.from_half(rolled, v)
        found = []
        for side in (1.0, -1.0):
            touch, x = FullArchTipOnTail.at_tips(full, w, "right", side)
            if touch.contact_margins(x)["angle"] <= 0.0:
                continue            # the right rod lies on the other side of the tail
            for p, ts, changes in self._mode_sets(touch, x, d):
                h = 1e-6 * ts * p.scale
                onto = (p.contact_margins(x + h)["tail_tip"]
                        - p.contact_margins(x - h)["tail_tip"]) > 0.0
                if (ts[-1] * d > 0 and onto
                        and self._rate(p, x, ts, "N_contact") > RATE_EPS * p.fh):
                    found.append((len(changes), len(found), p, x, ts, changes))
        if not found:
            return None
        *_, p, x, ts, changes = min(found, key=lambda f: f[:2])
        self._event("self_contact", p, x, end="right", ends="tip on tail", followed=True,
                    where=p.held_where(x), **{"from": "touching tips"},
                    mirror="the right tip onto the left tail; the mirror image has the left")
        self._record_changes(p, x, changes, "contact onset")
        return p, x, ts

    @staticmethod
    def _touch_not_held(full, u, where) -> str:
        """Why a touch of the full arch's arms is none that the model can hold (a
        rolled tip on the other's tail or loaded rod), as a sentence."""
        s_from = arcs_from_load(full, where)
        tips = [e for e in ENDS if at_tip(full, s_from[e], e)]
        springs = sorted(getattr(full, "spring_tails", ()))
        if springs and tips and (len(tips) == 2 or set(springs) - set(tips)):
            # a rolled spring tip on the other arm is held (spring_tip_on_arm.py),
            # unless that arm's own tail is a spring's too
            who = "The two tips meet" if len(tips) == 2 else f"The {tips[0]} tip meets the other arm"
            return (f"{who} while a spring pulls a rolled tail ({' and '.join(springs)}); the "
                    "model holds no contact on such an arm.")
        if not tips:
            return "Two points away from the tips meet; the model follows no such contact."
        if len(tips) == 2:
            return ("The two tips meet; the full arch does not follow touching tips (the "
                    "half arch does, on a symmetric scene).")
        end = tips[0]
        other = other_end(end)
        if end not in full.rolling_ends:
            on = ("end's rolled tail" if other in full.rolling_ends
                  and s_from[other] > float(u[IDX[other]]) else "arm")
            return (f"The {end} tip, standing on the substrate, meets the {other} {on}; the "
                    "model holds only a rolled tip.")
        state = ("lifted" if full.modes[other] == "lifted" else
                 "lying" if other in full.lying_ends else
                 "pressed" if other in full.pressed_ends else
                 "clamped" if full.seg[other].free != "theta" else "in another geometry")
        return (f"The {end} tip meets the {other} arm, whose end is {state}; the model "
                "does not hold a tip on such an arm.")

    def _held_transition(self, kind, end, prob, u, d):
        """The transitions of a tip held on the other's tail or arm (FullArchTipOnTail,
        FullArchTipOnArm): released where the push returns to zero, unless the tip
        would then cross what it rests on; a stop, saying where and why, at its other
        margins and at a fold, a branch point, an unroll, a lift-off or another
        contact, which the model does not follow. (problem, point, tangent or None,
        stopped), or None for the generic rules."""
        name = kind[len("held_"):] if kind.startswith("held_") else None
        if name == "push":
            free, v = prob.released(u)
            free, t, _ = self._settle(free, v, d)
            if not self._tip_would_cross(free, v, t):
                self._event("ends_separate", free, v, end=prob.toucher, ends=prob.TOUCH)
                return free, v, t, False
            why = (f"the push returns to zero, and released the tip would cross "
                   f"{prob.contact_name} (the arch would jump)")
        elif name in HELD_MARGINS:
            why = HELD_MARGINS[name].format(toucher=prob.toucher, other=prob.other,
                                            met=prob.contact_name)
        elif isinstance(prob, FullArchTipOnArm) and (
                (kind == "substrate_contact" and self._tip_lands(prob, u) == prob.other)
                or (kind == "unroll" and end == prob.other)):
            # the arm's own end rolls or unrolls under the held tip (tip_on_arm.py)
            prob, u = prob.switch_rolling(u, prob.other)
            self._event("rolling_contact" if kind == "substrate_contact" else "unroll",
                        prob, u, end=prob.other)
            return prob, u, None, False
        else:
            why = self._not_followed(kind, end, prob, u)
            if why is None:
                return None
        self._held_stop(prob, u, why)
        return prob, u, None, True

    @staticmethod
    def _not_followed(kind, end, prob, u):
        """What a transition that a contact model does not follow is, as a clause for
        the stop's message (a held tip, touching spring tips), or None for the
        transitions it does follow or leaves to the generic rules."""
        if kind in ("self_contact", "substrate_contact"):
            said = describe_contact(kind, prob, prob.contact_where(u, kind.split("_")[0]))
            return f"another contact comes: {said[0].lower()}{said[1:].rstrip('.')}"
        return {"unroll": f"the {end} end's rolled contact comes back to its tip",
                "fold": "the path folds: a snap would be due",
                # off a held contact's or the touching tips' own geometry
                "branch_point": "the path meets a branch point",
                # the held models keep both feet down (no one-foot geometry)
                "lift_off": f"the {end} end's contact force returns to zero"}.get(kind)

    def _spring_tips_meet(self, prob, u, touch, v, d):
        """Where the spring tails' tips meet on the axis: they push on each other
        (followed) if the push N grows with the loading; released, they would
        cross, so otherwise the run stops."""
        touch, t, _ = self._settle(touch, v, d)
        if self._rate(touch, v, t, "N_contact") > 0:
            self._event("self_contact", touch, v, gaps=prob.contact_gaps(u),
                        where=prob.contact_where(u, "self"), ends=touch.TOUCH,
                        followed=True, N_contact=0.0)
            return touch, v, t, False
        self._contact_stop("self_contact", prob, u, " The two tips meet on the axis, and no "
                           "quasi-static path goes on: pushing on each other they would "
                           "have to pull, and released they would cross.",
                           ends=touch.TOUCH, followed=False)
        return prob, u, None, True

    def _spring_tips_transition(self, kind, end, prob, u, d):
        """The transitions of the spring tails' touching tips
        (FullArchSpringTipsTouching): they separate where the push returns to zero,
        if the tips then move apart; the rest, which the model does not follow,
        stop the run, saying which. (problem, point, tangent or None, stopped), or
        None for the generic rules."""
        if kind == "tips_push":
            free, v = prob.released(u)
            free, t, _ = self._settle(free, v, d)
            # apart: each tip moves outward, away from the axis
            if self._rate(free, v, t, "dx_right") > 0:
                self._event("ends_separate", free, v, ends=prob.TOUCH)
                return free, v, t, False
            why = "their push returns to zero, and released they would cross"
        else:
            # (at a branch point: off the mirror image the tips would no longer meet)
            why = self._not_followed(kind, end, prob, u)
            if why is None:
                return None
        self._event("self_contact", prob, u, ends=prob.TOUCH, followed=False,
                    N_contact=prob.push(u))
        self.status = 2
        self.message = (f"{self.stop_message} The two tips push on each other on the axis "
                        f"while their springs pull them, and there {why}; the model follows "
                        "them no further.")
        return prob, u, None, True

    def _held_stop(self, prob, u, why):
        """Stop on a held tip, which the model follows no further."""
        self._event("self_contact", prob, u, end=prob.toucher, ends=prob.TOUCH,
                    where=prob.held_where(u), followed=False, N_contact=float(u[8]))
        self.status = 2
        self.message = (f"{self.stop_message} The {prob.toucher} tip is held on "
                        f"{prob.contact_name}, and there {why}; the model follows the hold "
                        "no further.")

    def _overlap_stop(self, prob, u, why="", **extra):
        """Stop where the touching tips' push returns to zero while the free tails
        would still overlap (STOP_AT_TAIL_OVERLAP)."""
        self._event("self_contact", prob, u, gaps=prob.contact_gaps(u), ends="touch",
                    followed=False, **extra)
        self.status = 2
        self.message = f"{self.stop_message} {STOP_AT_TAIL_OVERLAP}{why}"
