"""The contact rules of a loading run: rolling ends, touching tips, their transitions.

A mixin of ``protocol.Driver``. Each transition restarts the continuation from
the located event point in another model or geometry, named after what it
turns into what (COCO's "one segment per mode"):

* tip -> rolling (``rolling_contact``): the end's tangent reaches the substrate;
* rolling -> tip (``unroll``): the contact rolls back to the tip;
* rolling -> touching (``self_contact``, followed): the curled tails meet on the axis;
* touching -> rolling (``ends_separate``): the tips' push returns to zero and
  the free tails move apart; if they would overlap instead, the run stops;
* touching -> tip on the axis (``unroll``, at_axis): released, the contact
  rolls back to the tips while they still touch.

See half_arch.py and ends_touching.py for the mechanics of each geometry.
"""
from __future__ import annotations

import math

from .elastica.ends_touching import HalfArchEndsTouching
from .numerics.continuation import Event

STOP_AT_TAIL_OVERLAP = ("The tips' contact force returns to zero while the free tails would "
                        "still overlap: the contact moves from the tips onto the tails, which "
                        "the model does not follow.")


class ContactRules:
    """Needs from the host: ``tol``, ``status``, ``message``, ``_event``, ``_settle``
    and ``stop_message`` (the status-2 message)."""

    # -- which ends do what ------------------------------------------------------------
    @staticmethod
    def _slips(prob):
        """The slip directions a stuck end can start: a tip on the axis only outward."""
        return ("slip_out",) if getattr(prob, "at_axis", False) else ("slip_out", "slip_in")

    @staticmethod
    def _rolling_ends(prob):
        if prob.symmetric:
            return ("right",) if getattr(prob, "rolling", False) else ()
        return tuple(e for e in prob.ends if e in prob.rolling_ends)

    def _contact_events(self, prob):
        ev = []
        for end in self._rolling_ends(prob):
            # the contact has rolled back to the tip: the end lifts its tail again
            ev.append(Event(f"unroll:{end}", lambda u, t, e=end: prob.unroll_margin(u, e), -1))
        if isinstance(prob, HalfArchEndsTouching):
            # the tips stop pushing on each other
            ev.append(Event("separate:right", lambda u, t: u[4], -1))
        return ev

    def _tip_lands(self, prob, u):
        """The end whose tip itself meets the substrate (theta_end = pi), if it can
        roll; None for the other contacts, which stop the run."""
        if not hasattr(prob, "can_roll") or getattr(prob, "at_axis", False):
            return None
        obs = prob.observe(u)
        for end in prob.ends:
            if end in self._rolling_ends(prob) or not prob.can_roll(end):
                continue
            if abs(math.sin(obs[f"theta_end_{end}"])) <= max(1e-6, 100 * self.tol):
                return end
        return None

    def _tips_meet(self, prob, u) -> bool:
        """A self contact of a rolling half arch at its tail's tip (on the axis)."""
        if (not prob.symmetric or not getattr(prob, "rolling", False)
                or isinstance(prob, HalfArchEndsTouching)):
            return False
        return abs(prob.tip_x(u)) <= max(1e-6, 100 * self.tol) * prob.a

    @staticmethod
    def _tails_would_overlap(rolled, v, t) -> bool:
        """Whether the free tails of the rolling arch at v, moving along its tangent t
        (scaled; as ``_settle`` chose it, a snap's included), would cross the axis: the
        tips' contact force vanishing is then no separation."""
        t = t * rolled.scale
        eps = 1e-6
        return rolled.tip_x(v + eps * t) - rolled.tip_x(v - eps * t) < 0

    # -- the transitions ---------------------------------------------------------------
    def _contact_transition(self, kind, end, prob, u, d):
        """The transition an event calls for: (problem, point, tangent or None,
        stopped) to restart from, or None when the event is not one of these."""
        landing = self._tip_lands(prob, u) if kind == "substrate_contact" else None
        if landing:
            # Ends that land at the same point (a symmetric full arch) switch together,
            # before any mode is chosen for the new geometry.
            while landing:
                prob, u = prob.switch_rolling(u, landing)
                self._event("rolling_contact", prob, u, end=landing)
                landing = self._tip_lands(prob, u)
            return prob, u, None, False
        if kind == "unroll":
            if isinstance(prob, HalfArchEndsTouching):
                prob, u = prob.to_tip_at_axis(u)
                self._event("unroll", prob, u, end="right", at_axis=True)
                return prob, u, None, False
            prob, u = prob.switch_rolling(u, end)
            self._event("unroll", prob, u, end=end)
            return prob, u, None, False
        if kind == "self_contact" and self._tips_meet(prob, u):
            gaps = prob.contact_gaps(u)
            prob, u = HalfArchEndsTouching.from_rolling(prob, u)
            self._event("self_contact", prob, u, gaps=gaps, ends="touch", followed=True)
            return prob, u, None, False
        if kind == "separate":
            rolled, v = prob.to_rolling(u)
            rolled, t_roll, _ = self._settle(rolled, v, d)
            if self._tails_would_overlap(rolled, v, t_roll):
                self._event("self_contact", prob, u, gaps=prob.contact_gaps(u), ends="touch",
                            followed=False)
                self.status = 2
                self.message = f"{self.stop_message} {STOP_AT_TAIL_OVERLAP}"
                return prob, u, None, True
            self._event("ends_separate", rolled, v, end="right")
            return rolled, v, t_roll, False
        return None
