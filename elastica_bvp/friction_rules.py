"""The friction rules of a loading run: which ends stick and which slip at a point.

A mixin of ``protocol.Driver``. At a point the loading continues from, each
friction end is stuck (inside its cone, or on its edge and moving into it) or
slips (on the edge, moving the way its friction resists). ``_settle`` chooses
the modes one end at a time, the end whose margin falls fastest first, which
is cheap and right for one end at its limit. Two ends on their edges at once
(a full arch) can defeat it: the rules go round in a cycle, or the lead end's motion turns the tangent against the
loading while the other end was tested along the loading. There the modes
are chosen jointly (``_joint_modes``): every combination of the edge ends'
modes is tried, and one whose motion obeys the friction law at every end is
taken, a quasi-static one (the control moving the loading's way) first. This
is the rate problem of frictional contact, solved by enumeration: with two
ends it has at most four cases. If it has no solution, statics does not say
how the arch leaves the point: the snap then follows the one-end-at-a-time
route, and reports that its path does not obey friction everywhere
(``_path_obeys_friction``). If the joint route's snap finds no landing, the
driver tries the one-end-at-a-time route too. Along a jump only one joint
rule applies (``_others_stick``): where an end starts to slip, another that
would move backwards sticks.
"""
from __future__ import annotations

import itertools

import numpy as np

from .elastica.supports import departure, other_end, slip_sign
from .numerics.continuation import singular_to, tangent

RATE_EPS = 1e-7    # a rate this small (per unit scaled arclength) counts as zero


class FrictionRules:
    """Needs from the host: ``tol``, ``events``, ``_event``, ``_slips`` and ``_current``."""

    _fallback = None     # (events kept, (problem, tangent, stable)): see _joint_or

    @staticmethod
    def _rate(prob, u, t, name):
        """d(name)/d(sigma) along the scaled tangent t."""
        return float(prob.gradient(u, name) @ (t * prob.scale))

    def _limit_or_lift(self, kind, prob, u, t, end):
        """The event ``kind`` met by ``end`` at u, or ``lift_off`` where it is the
        end's friction limit (slip_out, slip_in) and its normal force vanishes at
        the same point (fy's root within 100 tol of u in scaled arclength,
        falling along t). There its cone has shrunk to a point and the margin's
        sign is round-off: the end leaves the substrate, it does not slip. (A
        166.6 deg arch's search, its load gone, found the left end's limit 3e-16
        in dy before its lift-off at tol 1e-9 and slid on at P ~ 1e-14; at 1e-8
        the lift-off came first.) On paths and on searches alike."""
        if kind not in ("slip_out", "slip_in"):
            return kind
        return "lift_off" if self._lifts_here(prob, u, t, end) else kind

    def _lifts_here(self, prob, u, t, end) -> bool:
        """Whether a unilateral end still down leaves the substrate at u: its f_y's
        root within 100 tol of u in scaled arclength, f_y falling along t."""
        if not prob.supports[end].unilateral or prob.modes[end] == "lifted":
            return False
        name = f"fy_{end}"
        return self._root_here(prob.observe(u)[name], self._rate(prob, u, t, name))

    def _root_here(self, value, rate) -> bool:
        """Whether a quantity falling along the path (its rate per unit scaled
        arclength) has its root within 100 tol of here."""
        return rate < 0 and abs(value) <= -100 * self.tol * rate

    def _limit_at_branch_point(self, prob, u, t, kind, end):
        """(kind, end) of a path event, or a stuck end's friction limit where the
        event is the full arch's branch point and that limit's root lies within
        100 tol of u in scaled arclength, the margin falling along t.

        Under a free indenter with one end slipping, the path's Jacobian is
        singular where the other end reaches its friction limit: there both ends
        are on their cones' edges with Q = 0, the pair that has no regular path
        (the -4 stop), and the bordered determinant changes sign at the limit's
        root (to 1e-11 in dy by shooting, a 96.6 deg arch at mu = 0.55). Which
        of the two is located first is the tol's and the method's: by
        collocation a 96.6 deg arch at mu = 0.590 located the branch point 2.5e-7
        in dy (25 tol) short of the limit, and the half arch's run searched on
        from it as from a sway, stopping -2 where the full arch stopped -4."""
        if (kind != "branch_point" or prob.symmetric or getattr(prob, "indenter", None) != "free"
                or not any(slip_sign(prob.modes[e]) for e in prob.ends)):
            return kind, end
        obs = prob.observe(u)
        for e in prob.ends:
            sup = prob.supports[e]
            if prob.modes[e] != "stuck" or not sup.has_friction:
                continue
            margin = sup.friction_margin(self._end_forces(obs, e))
            rate = self._margin_rate(prob, t, e)
            for slip in self._slips(prob):
                if self._root_here(margin[slip], rate[slip]):
                    return slip, e
        return kind, end

    @staticmethod
    def _end_forces(obs, end):
        return {"fx": obs[f"fx_{end}"], "fy": obs[f"fy_{end}"]}

    def _settle(self, prob, u, d, t=None, last=None):
        """Choose the admissible modes at u for loading direction d.

        Returns (problem, tangent, stable): stable is False when the admissible
        motion can only start against the loading (a snap is due). ``last`` is
        the end whose mode changed last: its motion orients the tangent.

        The rules can go round in a cycle: both ends slipping, one would reverse
        and sticks, then its friction limit makes it slip again. The cycle's own
        events are taken back and the modes are chosen jointly
        (``_joint_modes``). If no combination obeys the friction law, the rate
        problem has no solution: a snap is due along the first set of the cycle,
        and its path is the fallback's (the snap event's path_obeys_friction).
        """
        hint = np.zeros(len(u))
        hint[-1] = d
        self._fallback = None
        seen = {}         # mode set -> (events recorded, last end) when first met
        for _ in range(4 * len(prob.ends) + 2):
            key = tuple(sorted(prob.modes.items()))
            if key in seen:
                n_events, last = seen[key]
                del self.events[n_events:]
                return self._joint_or(self._unstable(prob, u, hint, last), u, d)
            seen[key] = (len(self.events), last)
            self._current = prob
            if (self._no_horizontal_hold(prob) and not getattr(prob, "substrate_contacts", ())
                    and singular_to(prob, u, self.tol)):
                # every end slips under a free indenter, and the set is singular
                # beyond its rigid slide: whether the solver returns a tangent is
                # round-off's (an 88.6 deg arch on its sway raised at tol 1e-9, and at
                # 1e-6 its rules went on from a tangent, back down a stuck branch).
                # Not with a rod held on the substrate: its contact can hold the
                # arch, and at its touch it is singular to tol with a path on
                raise np.linalg.LinAlgError("both ends slip at a singular point")
            t = tangent(prob, u, (hint / prob.scale) if t is None else t)
            obs = prob.observe(u)
            # Of the stuck ends on their cones' edges that the motion would carry
            # out, the one whose margin falls fastest slips first, whatever the
            # order of the ends: the mirror image of a scene then takes the same
            # route. (At a free indenter's start the far end's margin falls faster
            # than the near one's; the near end taken first led to -4.)
            leaving = []
            for end in prob.ends:
                sup = prob.supports[end]
                if not (sup.has_friction and prob.modes[end] == "stuck"):
                    continue
                rate = self._margin_rate(prob, t, end)
                leaving += [(rate[slip], end, slip) for slip in self._on_edge(prob, obs, end)
                            if rate[slip] < 0]
            if leaving:
                _, end, slip = min(leaving, key=lambda c: c[0])
                prob = self._depart(prob, u, end, slip)     # a friction end: it slips
                last, t = end, None
                continue
            slipping = [e for e in prob.ends if slip_sign(prob.modes[e])]
            if not slipping:
                return prob, t, True
            lead = last if last in slipping else slipping[0]
            if slip_sign(prob.modes[lead]) * self._rate(prob, u, t, f"dx_{lead}") < 0:
                t = -t
            changed = False
            for end in slipping:
                if end != lead and slip_sign(prob.modes[end]) * self._rate(prob, u, t, f"dx_{end}") < 0:
                    prob = prob.with_modes({end: "stuck"}, {end: obs[f"dx_{end}"]})
                    self._event("slip_to_stick", prob, u, end=end, reason="would reverse")
                    changed = True
            if changed:
                t = None
                continue
            self._current = prob
            if t[-1] * d < 0 and not self._consistent(prob, u, t):
                # the lead end's motion turned the tangent round, and a stuck end on
                # its cone's edge (checked along the loading) would now leave the cone
                return self._joint_or((prob, t, False), u, d)
            return prob, t, bool(t[-1] * d > 0)
        return prob, (tangent(prob, u, hint / prob.scale) if t is None else t), True

    def _mirror_departs(self, prob, u, obs, end, slip) -> dict:
        """Where ``end`` slips on the full arch of a symmetric scene, from a
        mirror-symmetric state: its mirror end, stuck on its own cone's edge the
        same way, slips with it ({that end: slip}, else {}), as on the half arch.
        One at a time, under a free indenter the other end's margin stayed at its
        edge to round-off (the indenter gives both ends one horizontal force and,
        by symmetry, one vertical load), and where round-off let it slip the pair
        had no path (-4), while the half arch went on; together, the slide is fixed
        by symmetry (``gauged``). Under a held indenter the other end's margin can
        rise once one end slips, and the rules took that asymmetric path of the
        rate problem (a 171.8 deg arch, mu = 0.36, under force control: the left
        end slipped, rolled, and snapped at P = 3.23) where the symmetric one,
        both ends slipping, obeys friction too and is the half arch's."""
        other = other_end(end)
        if (prob.symmetric or not getattr(prob, "symmetric_scene", False)
                or prob.modes.get(other) != "stuck" or not prob.supports[other].has_friction
                or slip not in self._on_edge(prob, obs, other)
                or not self._symmetric_state(prob, u)):
            return {}
        return {other: slip}

    def _joint_or(self, greedy, u, d):
        """The joint choice at u, else the one-end-at-a-time rules' ``greedy``.

        Where no mode set continues the loading (a snap), the jump's route is not
        fixed by statics: the joint choice's is tried first, and the greedy one
        is kept in ``_fallback`` (with the events it had) for the driver to try
        if the first finds no landing.
        """
        n_events = len(self.events)
        joint = self._joint_modes(greedy[0], u, d)
        if joint is None:
            return greedy
        if not joint[2]:
            self._fallback = (n_events, greedy)
        return joint

    def _unstable(self, prob, u, hint, last):
        """The mode set's tangent with its lead end moving the way it slips; unstable."""
        t = tangent(prob, u, hint / prob.scale)
        slipping = [e for e in prob.ends if slip_sign(prob.modes[e])]
        lead = last if last in slipping else slipping[0]
        if slip_sign(prob.modes[lead]) * self._rate(prob, u, t, f"dx_{lead}") < 0:
            t = -t
        self._current = prob
        return prob, t, False

    @staticmethod
    def _force_index(prob, end):
        if prob.symmetric:
            return 1, 2
        return (1, 2) if end == "right" else (4, 5)

    def _margin_rate(self, prob, t, end):
        """The rates of an end's friction margins along the scaled tangent t (the
        margins are linear in the forces)."""
        i_fx, i_fy = self._force_index(prob, end)
        return prob.supports[end].friction_margin({"fx": t[i_fx] * prob.scale[i_fx],
                                                   "fy": t[i_fy] * prob.scale[i_fy]})

    def _on_edge(self, prob, obs, end):
        """The slip directions whose friction limit a stuck end is at (``_edges``)."""
        return self._edges(prob, prob.supports[end], self._end_forces(obs, end))

    def _edges(self, prob, sup, forces):
        """The slip directions whose friction limit a stuck point under ``forces``
        (f_x, f_y) is at: exactly (the stress-free start, a held contact's touch) or
        just past it (a located event). A margin that is merely small is no edge:
        the friction event catches the crossing, located, if it comes."""
        margin = sup.friction_margin(forces)
        return [s for s in self._slips(prob) if margin[s] <= 1e-3 * self.tol * prob.f]

    def _friction_points(self, prob, u, t, obs):
        """Where friction acts, each as (support, mode, its dx's name, its forces
        (f_x, f_y), and a function giving the rates of its friction margins along
        t): the ends, and the contacts of a rod held on a friction end's substrate
        (rod_on_substrate.py), whose slide stands for dx and push (T, N) for
        (f_x, f_y)."""
        out = [(prob.supports[e], prob.modes[e], f"dx_{e}", self._end_forces(obs, e),
                lambda e=e: self._margin_rate(prob, t, e)) for e in prob.ends]
        for e in getattr(prob, "substrate_contacts", ()):
            T, N = f"T_substrate_{e}", f"N_substrate_{e}"
            out.append((prob.supports[e], prob.contact_mode(e), f"slide_substrate_{e}",
                        {"fx": obs[T], "fy": obs[N]},
                        lambda sup=prob.supports[e], T=T, N=N: sup.friction_margin(
                            {"fx": self._rate(prob, u, t, T), "fy": self._rate(prob, u, t, N)})))
        return [p for p in out if p[0].has_friction]

    def _consistent(self, prob, u, t) -> bool:
        """Whether motion along t obeys the friction law at every friction point
        (``_friction_points``): a stuck one on its cone's edge moves into the cone
        (a held contact at its touch, where N = T = 0, is on both edges), a
        slipping one the way it slips."""
        obs = prob.observe(u)
        for sup, mode, dx, forces, margin_rate in self._friction_points(prob, u, t, obs):
            sgn = slip_sign(mode)
            if sgn and sgn * self._rate(prob, u, t, dx) < -RATE_EPS:
                return False
            if mode == "stuck":
                edges = self._edges(prob, sup, forces)
                if edges and any(margin_rate()[s] < -RATE_EPS * prob.f for s in edges):
                    return False
        return True

    def _joint_modes(self, prob, u, d):
        """The modes of all edge ends chosen at once (the rate problem).

        Returns (problem, tangent, stable) for the admissible combination with
        the fewest mode changes, a quasi-static one (stable) before one that
        can only move against the loading (a snap along it); None if no
        combination obeys the friction law. The changes are recorded as events.

        Not used along a jump: there, going back along an all-stuck path is
        always admissible and would undo the jump.
        """
        found = []
        for p, t, changes in self._mode_sets(prob, u, d):
            stable = bool(t[-1] * d > 0)
            found.append((not stable, len(changes), len(found), p, t, changes))
        if not found:
            return None
        *_, p, t, changes = min(found, key=lambda f: f[:3])
        self._record_changes(p, u, changes, "joint friction rule")
        self._current = p
        return p, t, bool(t[-1] * d > 0)

    def _mode_sets(self, prob, u, d):
        """Each mode set the friction law allows at u, with a tangent along which
        it obeys it: (problem, tangent, changes), both ways along the path. A
        slipping end may slip on or stick; a stuck end on its cone's edge may
        stick or slip."""
        obs = prob.observe(u)
        choices = []
        for end in prob.ends:
            sup, mode = prob.supports[end], prob.modes[end]
            if sup.has_friction and slip_sign(mode):
                choices.append([(end, mode), (end, "stuck")])
            elif sup.has_friction and mode == "stuck":
                choices.append([(end, "stuck")] + [(end, s) for s in self._on_edge(prob, obs, end)])
        hint = np.zeros(len(u))
        hint[-1] = d
        combos = list(itertools.product(*choices))
        groups = [combos]
        if (len(choices) == 2 and prob.modes["left"] == prob.modes["right"]
                and self._symmetric_state(prob, u)):
            # a symmetric scene's mirror-symmetric state on the full arch: the
            # mode sets that treat both ends alike first, the half arch's; only
            # where none obeys friction the others. By fewest changes alone, one
            # end stuck at a fold of a 159.5 deg arch's unroll (mu = 0.276) where
            # the half arch stuck both, and the full arch's path went asymmetric
            alike = [c for c in combos if c[0][1] == c[1][1]]
            groups = [alike, [c for c in combos if c[0][1] != c[1][1]]]
        for group in groups:
            found = False
            for combo in group:
                changes = {e: m for e, m in combo if m != prob.modes[e]}
                anchors = {e: obs[f"dx_{e}"] for e, m in changes.items() if m == "stuck"}
                p = prob.with_modes(changes, anchors) if changes else prob
                try:
                    t = tangent(p, u, hint / p.scale)
                except np.linalg.LinAlgError:
                    continue            # this combination has no regular path here
                for sign in (1, -1):
                    if self._consistent(p, u, sign * t):
                        found = True
                        yield p, sign * t, changes
            if found:
                return

    def _depart(self, prob, u, end, slip, **extra):
        """A stuck end whose friction margin ``slip`` reached zero at u: it slips that
        way (``stick_to_slip``); a frictionless tip held on the axis leaves it free
        instead (``ends_separate`` with ``at_axis``: its mirror's push is zero there)."""
        mode = departure(prob.supports[end], slip)
        obs = prob.observe(u)
        pair = {} if mode == "free" else self._mirror_departs(prob, u, obs, end, slip)
        prob = prob.with_modes({end: mode, **pair})
        if pair and prob.indenter == "free":
            prob.slide_gauge = obs["x_p"]           # with_modes made prob a copy
        if mode == "free":
            self._event("ends_separate", prob, u, end=end, at_axis=True, **extra)
        else:
            for e in [end, *pair]:
                self._event("stick_to_slip", prob, u, end=e, direction=slip, **extra,
                            **({"slide": "fixed by symmetry"}
                               if getattr(prob, "gauged", False) else {}))
        return prob

    def _record_changes(self, p, u, changes, reason):
        for end, mode in changes.items():
            if mode == "stuck":
                self._event("slip_to_stick", p, u, end=end, reason=reason)
            else:
                self._event("stick_to_slip", p, u, end=end, direction=mode, reason=reason)

    def _oriented(self, prob, u, t_prev, end, sgn):
        """The tangent at u nearest t_prev, turned so that ``end`` moves the way
        it slips (sgn)."""
        t = tangent(prob, u, t_prev)
        return t if sgn * self._rate(prob, u, t, f"dx_{end}") >= 0 else -t

    def _others_stick(self, prob, u, t, end, sgn):
        """During a jump, where ``end`` starts to slip: another slipping end that
        would move backwards along the new path sticks, if the path then obeys
        friction at every end (its slip_to_stick event cannot fire: its rate is
        negative from the start). Otherwise the jump goes on as it was."""
        if self._consistent(prob, u, t):
            return prob, t
        obs = prob.observe(u)
        back = {e: "stuck" for e in prob.ends if e != end and slip_sign(prob.modes[e])
                and slip_sign(prob.modes[e]) * self._rate(prob, u, t, f"dx_{e}") < 0}
        if not back:
            return prob, t
        p = prob.with_modes(back, {e: obs[f"dx_{e}"] for e in back})
        try:
            t2 = self._oriented(p, u, t, end, sgn)
        except np.linalg.LinAlgError:
            return prob, t
        if not self._consistent(p, u, t2):
            return prob, t
        for e in back:
            self._event("slip_to_stick", p, u, end=e, during="snap", reason="would reverse")
        return p, t2

    def _others_hold(self, prob, u, t_prev, end, sgn):
        """During a jump, where ``end`` starts to slip while every other end slips
        under a free indenter: that mode set's only motion at the point is a rigid
        sideways slide at fixed load (the two friction forces balance only under
        equal loads, and nothing holds the arch horizontally). The slide carries
        every end the way ``end`` slips, so the others would move backwards: they
        stick, if the path then obeys friction at every end. (Asked of the mode
        set's own tangent, as ``_others_stick`` does, the answer was round-off's
        where that set is singular beyond the slide: on a 95.4 deg arch's sway
        one BLAS kernel raised, another gave a direction.) Returns
        (problem, tangent, why): (prob, None, why the others cannot stick) where
        they cannot, the rigid slide."""
        obs = prob.observe(u)
        held = {e: "stuck" for e in prob.ends if e != end and slip_sign(prob.modes[e])}
        p = prob.with_modes(held, {e: obs[f"dx_{e}"] for e in held})
        try:
            # the held path can be singular here too (a 95.4 deg arch on its sway,
            # at 3e-8: where it went then was round-off's, by tol and BLAS kernel)
            t = (None if singular_to(p, u, self.tol)
                 else self._oriented(p, u, t_prev, end, sgn))
        except np.linalg.LinAlgError:
            t = None
        if t is None:
            return prob, None, " Sticking the other end gives a singular path there too."
        if not self._consistent(p, u, t):
            return prob, None, " Sticking the other end gives a path that breaks friction."
        if any(self._margin_rate(p, t, e)[s] <= RATE_EPS * p.f
               for e in held for s in self._on_edge(p, obs, e)):
            # the held end would stay on its cone's edge: the path runs along the
            # states with both ends at their limits, and sticking the ends by turns
            # follows it only as a zigzag decided by round-off (a 93.8 deg arch,
            # collocated at tol 1e-9: some 60 turns, each at a rate below 3e-9)
            return prob, None, (" Sticking the other end gives a path along which it stays "
                                "on its cone's edge (its margin's rate within round-off of "
                                "zero): both ends would go on at their limits together.")
        for e in held:
            self._event("slip_to_stick", p, u, end=e, during="snap",
                        reason="would reverse")
        return p, t, ""

    def _path_obeys_friction(self, rows, prob) -> bool:
        """Whether a jump's path, as followed (rows in order), obeys the friction
        law at every end: a slipping end moves only the way it slips, a stuck end
        stays in its cone. False where the rate problem had no solution on the
        way (no mode set obeys it) and the path is the fallback's."""
        return self._friction_offence(rows, prob) is None

    def _friction_offence(self, rows, prob):
        """The first row of a jump's path that breaks the friction law, as (end,
        dy, what it does), or None (see ``_path_obeys_friction``)."""
        step = 10 * self.tol
        for a, b in zip(rows, rows[1:]):
            for end in prob.ends:
                sup = prob.supports[end]
                if not sup.has_friction:
                    continue
                mode = b[f"state_{end}"]
                sgn = slip_sign(mode)
                if sgn and mode == a[f"state_{end}"] and \
                        sgn * (b[f"dx_{end}"] - a[f"dx_{end}"]) < -step:
                    return end, a["dy"], "moves against the way it slips"
                if mode == "stuck" and \
                        abs(b[f"fx_{end}"]) > sup.mu * b[f"fy_{end}"] + 100 * self.tol * prob.f:
                    return end, b["dy"], "leaves its friction cone while stuck"
        return None
