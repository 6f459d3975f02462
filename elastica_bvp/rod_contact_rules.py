"""The contact rules of an arm's rod held on the substrate (rod_on_substrate.py).

A mixin of ``protocol.Driver``, beside ``contact_rules.ContactRules``. Between an
end and the load point, a deep or off-centre arch's rod can come down onto the
substrate; the full arch then holds it there at one contact point, with the
contact's push N (and, on a friction end's substrate, its friction T) among the
unknowns. The transitions, each restarting the continuation from the located
event point:

* touch -> held (``substrate_contact``, followed): where, in a mode set the
  friction law allows, the push grows with the loading; a friction end's contact
  sticks where it touched, or slips either way as the law allows (sticking first);
* held -> free (``substrate_release``): the push returns to zero and the rod lifts;
* stuck -> slipping (``substrate_slip``): the contact at its friction cone's
  edge, moving the way it slips;
* slipping -> stuck (``substrate_stick``): where its slide reverses (and at a
  turning waypoint: ``protocol.Driver._restick``).

The run stops, saying where and why, where none of these goes on: a touch that
held would pull and released would cross, a release that would cross, an unstable
slip, the contact point reaching the load point or the end, the rod coming to lie
along the substrate (a line contact) or touching it a second time.
"""
from __future__ import annotations

import itertools

import numpy as np

from .elastica.arch import recast
from .elastica.ends_touching import HalfArchEndsTouching
from .elastica.full_arch import FullArch
from .elastica.rod_on_substrate import FullArchRodOnSubstrate
from .elastica.supports import slip_sign
from .friction_rules import RATE_EPS
from .numerics.continuation import Event, singular_to, tangent


class RodContactRules:
    """Mixin: a rod held on the substrate. Needs the Driver's ``_event``,
    ``_contact_stop``, ``_ends_event``, ``_mode_sets``, ``_settle``,
    ``_consistent``, ``_rate``, ``_record_changes``, ``tol`` and ``stop_message``."""

    def _rod_events(self, prob):
        """A held rod's events: its push, its contact point's room toward the load
        point and toward the end, a stuck contact's friction margins; a slipping one
        sticks again where its slide reverses. None where no rod is held."""
        if not isinstance(prob, FullArchRodOnSubstrate):
            return []
        ev = []
        for end in prob._contacts():
            for name in prob.margin_names(end):
                ev.append(Event(f"rod_{name}:{end}", lambda u, t, e=end, k=name:
                                prob.contact_margins(u)[f"{k}:{e}"], -1))
            sgn = slip_sign(prob.contact_mode(end))
            if sgn:
                slide = f"slide_substrate_{end}"
                ev.append(Event(f"rod_stick:{end}", lambda u, t, k=slide, sgn=sgn:
                                sgn * self._rate(prob, u, t, k), -1,
                                of=lambda u, k=slide, sgn=sgn: sgn * prob.observe(u)[k],
                                noise=10 * self.tol, floor=RATE_EPS))
        return ev

    @staticmethod
    def _rod_touches(prob, u):
        """Where a located substrate contact is the touch of an arm's rod between
        an end and the load point, as FullArchRodOnSubstrate holds it: (full arch, its
        point, {end: arc length from the load point}), the half arch handing over
        to the full with both arms touching; else None."""
        s = float(prob.contact_where(u, "substrate")["s"])
        if prob.symmetric:
            if (isinstance(prob, HalfArchEndsTouching) or getattr(prob, "at_axis", False)
                    or any(getattr(prob, g, False) for g in ("rolling", "pressed", "lying"))):
                return None
            full, v = FullArch.from_half(prob, u)
        else:
            full, v = prob, u
            if full.method != "shooting" and not full.substrate_contacts:
                # only shooting holds a rod on the substrate: the collocated full
                # arch goes on by shooting, as the half arch's hand-over does
                # (from_half), so that solver.model = "full" gives the same answer
                # (a 172.9 deg clamped arch, collocated, stopped at the touch on the
                # full arch and went on from it on the half arch)
                full = recast(full, FullArch)
        if prob.symmetric or (not prob.substrate_contacts
                              and prob.is_mirror_symmetric(u, max(1e-6, 100 * prob.tol))):
            # a symmetric state: the mirror point touches too (the half arch's -s)
            spots = {"right": abs(s), "left": -abs(s)}
        else:
            spots = {"right" if s > prob.s_e else "left": s}
        touches = {}
        for end, s in spots.items():
            if FullArchRodOnSubstrate.touching_end(full, {"s": s}) != end:
                return None
            touches[end] = abs(s - full.s_e)
        return full, v, touches

    def _hold_rod(self, prob, u, d, during_snap=False):
        """At a located touch of an arm's rod on the substrate: held there
        (FullArchRodOnSubstrate, followed) where in a mode set the friction law
        allows the push grows with the loading; a friction end's contact sticks,
        or slips either way, as the law allows (sticking first). Where nothing
        does, held it would have to pull or slip against its friction, and
        released the rod would cross the substrate: the run stops. On a snap's
        search the held geometry is entered as it is (N = T = 0, a friction end's
        contact stuck, its cone's events then making it slip), the search
        orienting its branch, and a touch it cannot hold is left to the search's
        own stop. (problem, point, tangent, stopped), or None where the touch is
        none this model holds."""
        found = self._rod_touches(prob, u)
        if found is None:
            return None if during_snap else self._held_rod_touches(prob, u)
        rough = [e for e in found[2] if found[0].supports[e].has_friction]
        started = FullArchRodOnSubstrate.start(*found)
        if started is None:
            return None
        held, w = started
        ends = held._contacts() if prob.symmetric else list(found[2])
        ts, changes = None, {}
        # On a snap's search the touch is entered as it is, unless that set has no
        # regular path: then the laws are chosen jointly, as on a path, with the
        # push growing whichever way the control moves. (A 131.4 deg arch's load
        # point came down to 2.9e-5 above the substrate, its rod touching 0.007
        # from it: with both feet slipping and the contact stuck, T traded
        # against Q through that short, almost rigid stretch, singular at 1.7e-8,
        # and at tol 1e-9 the corrector failed off it while the contact left its
        # cone unseen.) Singular to SINGULAR alone, whatever the tol: with 100 tol
        # a 178.8 deg arch's touch beside its clamp, at 4.6e-5, was singular at
        # tol 1e-6 and not at 1e-7, and the two took different routes.
        joint = not during_snap or singular_to(held, w, 0.0)
        if joint:
            # a friction end's contact sticks where it touched, or slips either way
            options = []
            for laws in itertools.product(*[[(e, m) for m in ("stuck", "slip_out", "slip_in")]
                                            for e in rough]):
                h = held.with_contact_modes(dict(laws)) if laws else held
                slips = sum(m != "stuck" for _, m in laws)
                # (the mode sets obey the law at the contacts too: _consistent)
                for p, t, ch in self._mode_sets(h, w, d):
                    if during_snap and singular_to(p, w, 0.0):
                        continue
                    if ((during_snap or t[-1] * d > 0)
                            and all(self._rate(p, w, t, f"N_substrate_{e}")
                                    > RATE_EPS * p.fh for e in ends)):
                        options.append((len(ch) + slips, len(options), p, t, ch))
            if options:
                *_, held, ts, changes = min(options, key=lambda o: o[:2])
            elif not during_snap:
                self._contact_stop("substrate_contact", prob, u, " Held there, the rod's "
                                   "contact would have to pull, or slip against its friction, "
                                   "and released the rod would cross the substrate: no "
                                   "quasi-static path goes on (the arch would jump).",
                                   followed=False)
                return prob, u, None, True
            # (on a search, with no set regular either: entered as it is, as before)
        law = {"contact_mode": held.contact_mode(ends[0])} if rough else {}
        self._ends_event("substrate_contact", held, w, ends, where=held.contact_point(w, ends[0]),
                         ends="rod on substrate", followed=True, **law)
        self._record_changes(held, w, changes, "contact onset")
        return held, w, ts, False

    def _held_rod_touches(self, prob, u):
        """A located substrate contact on an arm whose rod is held already: at its
        contact, the rod comes to lie along the substrate (a line contact); away
        from it, a second contact. Neither is followed: the run stops, saying
        which. (problem, point, None, True), or None for other contacts."""
        if not isinstance(prob, FullArchRodOnSubstrate):
            return None
        where = prob.contact_where(u, "substrate")
        end = "right" if where["s"] > prob.s_e else "left"
        if end not in prob.substrate_contacts:
            return None
        at = prob.observe(u)[f"s_substrate_{end}"]
        why = ("at its contact the rod comes to lie along the substrate (its curvature "
               "there through zero): a line contact" if abs(where["s"] - at) <= 0.02 else
               f"it touches the substrate a second time (held at s = {at:.4g})")
        self._contact_stop("substrate_contact", prob, u, f" The {end} arm's rod is held on "
                           f"the substrate already, and {why}; the model follows neither.",
                           end=end)
        return prob, u, None, True

    @staticmethod
    def _gap_opens(free, v, t) -> bool:
        """Whether the free arch at v, moving along its tangent t (scaled), lifts its
        rod off the substrate where it was held (its substrate gap grows)."""
        t = t * free.scale
        eps = 1e-6
        return (free.contact_gaps(v + eps * t)["substrate"]
                > free.contact_gaps(v - eps * t)["substrate"])

    def _rod_transition(self, kind, end, prob, u, d, during_snap=False):
        """The transitions of a rod held on the substrate: released where its push
        returns to zero, if the rod then lifts; a friction end's contact slipping
        at its cone's edge, if it then moves the way it slips, and sticking where
        its slide reverses; else, and where the contact point reaches the load
        point or the end, a stop that says where and why. On a snap's search
        (``during_snap``) the new geometry is entered along its own branch: a
        slipping contact's tangent is oriented the way it slips, the others' by
        the search (``_entering``)."""
        name = kind[len("rod_"):]
        if name in ("slip_out", "slip_in"):
            # a stuck contact at its friction cone's edge: it slips the way T pushes
            # it, if then it moves that way along the loading
            slipping = prob.with_contact_modes({end: name})
            if during_snap:
                t = tangent(slipping, u, np.eye(len(u))[-1] * d / slipping.scale)
                if slip_sign(name) * self._rate(slipping, u, t, f"slide_substrate_{end}") < 0:
                    t = -t
                self._event("substrate_slip", slipping, u, end=end, direction=name,
                            where=slipping.contact_point(u, end))
                return slipping, u, t, False
            slipping, t, stable = self._settle(slipping, u, d)
            if stable and self._consistent(slipping, u, t):
                self._event("substrate_slip", slipping, u, end=end, direction=name,
                            where=slipping.contact_point(u, end))
                return slipping, u, t, False
            why = ("its contact reaches the edge of its friction cone, and slipping there "
                   "it would move against its friction: an unstable slip, from which the "
                   "model does not follow a snap")
            return self._rod_stop(prob, u, end, why)
        if name == "stick":
            # the slipping contact's slide reverses: it sticks where it is
            stuck = prob.with_contact_modes(
                {end: "stuck"}, {end: prob.observe(u)[f"slide_substrate_{end}"]})
            self._event("substrate_stick", stuck, u, end=end, reason="slip velocity reversed")
            return stuck, u, None, False
        if name == "release":
            # a symmetric pair's pushes return to zero together: both rods released
            both = [e for e in prob._contacts() if e == end or abs(
                prob.observe(u)[f"N_substrate_{e}"]) <= 100 * self.tol * prob.f]
            free, v = prob, u
            for e in both:
                free, v = free.released(v, e)
            if during_snap:          # the search enters the free arch where its gap opens
                self._ends_event("substrate_release", free, v, both)
                return free, v, None, False
            free, t, _ = self._settle(free, v, d)
            if self._gap_opens(free, v, t):
                self._ends_event("substrate_release", free, v, both)
                return free, v, t, False
            why = "its push returns to zero, and released the rod would cross the substrate"
        else:
            why = {"load": "the contact point rolls along the arm to the load point",
                   "end": "the contact point rolls along the arm to its end"}[name]
        return self._rod_stop(prob, u, end, why)

    def _rod_ends_here(self, prob, u, kind, end):
        """A path event (fold, limit or branch point) located within tol of where a
        held rod's contact point reaches the load point or the end is that stop,
        where this model ends: (kind, end) of the rod's event then, else the
        event's own. As the stretch between them shrinks to nothing, the other
        load's rate and the Jacobian's determinant go to zero with it, and their
        signs there are round-off's (a 41.0 deg hinged arch under force control
        reported a limit point and a branch point 2.6e-9 in arclength short of its
        stop at tol 1e-6, and searched on from them; at 1e-9 it stopped)."""
        if not isinstance(prob, FullArchRodOnSubstrate):
            return kind, end
        margins = prob.contact_margins(u)
        for e in prob._contacts():
            for name in ("load", "end"):
                if margins[f"{name}:{e}"] <= self.tol:
                    return f"rod_{name}", e
        return kind, end

    def _rod_stop(self, prob, u, end, why):
        """Stop at a held rod's transition the model does not follow, saying why."""
        self._event("substrate_contact", prob, u, end=end, where=prob.contact_point(u, end),
                    ends="rod on substrate", followed=False,
                    N_substrate=float(prob.observe(u)[f"N_substrate_{end}"]))
        self.status = 2
        self.message = (f"{self.stop_message} The {end} arm's rod is held on the substrate, "
                        f"and there {why}; the model follows the contact no further.")
        return prob, u, None, True
