"""The branch-point rules of a loading run: leave a symmetric path at a sidesway
point, or come back to it. A mixin of ``protocol.Driver``.

* ``branch_point`` (loading): a symmetric state meets an antisymmetric
  (sidesway) mode, or the full arch's bordered determinant changes sign. The
  run records it and, unless ``follow = "symmetric"``, steps onto the
  bifurcating branch along the mode (onto the full arch if it was on the half).
* ``branch_point`` with ``rejoined`` (unloading): a sidesway branch followed
  back to its branch point folds there in the control, a pitchfork whose other
  half is the mirror image; the path carries on along the symmetric branch.
  On a scene with no mirror image of its own (a hinge and a spring under a
  free indenter are two springs' twin) the return to a branch point the run
  left steps back onto the branch left there (``"followed": "original"``).

Both steps leave the singular point by one corrector step along the chosen
direction: the hyperplane orthogonal to it misses the branch arrived on, so
Newton lands on the other one (BifurcationKit's and AUTO's branch switching).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .elastica.arch import recast
from .elastica.full_arch import SYMMETRIC_STATE, FullArch
from .elastica.full_arch_collocation import FullArchCollocation
from .elastica.supports import slip_sign
from .friction_rules import RATE_EPS
from .numerics.continuation import (correct_at_control, newton, newton_at_control,
                                   singular_to, tangent)

# scaled distances along the new direction, off the branch point: the first that
# Newton converges from
BRANCH_OFFSETS = (1e-3, 4e-3, 1.6e-2)
# scaled distances on from that step, along its tangent, where the control's rate
# there is round-off's (``_clear_of_vertex``)
VERTEX_PROBES = (5e-3, 1e-2, 2e-2, 4e-2)
MIRROR_KEY = 1e-6       # a mode's load-point component below this (unit mode) is round-off
VERTEX_EPS = 1e-2       # scaled sway amplitude below which a sway branch is at its branch point
JUMP_RETRIES = 40       # steps taken back for branch jumps, per run
HELD = "held by friction"   # _sway_sticks: the symmetric branch goes on


@dataclass(frozen=True)
class _BranchLeft:
    """A branch point of a scene with no mirror image of its own where the run
    stepped onto the bifurcating branch: the model's signature, the point, and
    the mode it left along (scaled, unit)."""
    signature: tuple
    u: np.ndarray
    mode: np.ndarray


class BranchRules:
    """Needs from the host: ``tol``, ``follow``, ``status``, ``message``, ``points``,
    ``models_used``, ``_event``, ``_record``, ``_end_events``, ``_rate``,
    ``_oriented`` and ``_margin_rate`` (friction_rules.py) and ``stall_message``
    (status -1's)."""

    _jumps = 0           # branch jumps taken back so far in this run
    _left = ()           # the branch points of asymmetric scenes left so far (_BranchLeft)

    def _step_off(self, prob, u, w, failure, branch="stable"):
        """One corrector step from the branch point u along the scaled unit direction
        w: (problem, point, tangent there), or the point itself and no tangent with
        status -1 when Newton fails. The point is recorded on ``branch`` (a snap's
        search records its path as ``unstable``)."""
        for offset in BRANCH_OFFSETS:
            # near the branch point J is singular, and at a tight tol Newton can
            # fail there (noise amplified along the kernel): a step further off
            out = newton(prob, u + offset * w * prob.scale, w, self.tol)
            if out is not None:
                break
        if out is None:
            self.status = -1
            self.message = f"{self.stall_message} {failure}"
            return prob, u, None
        u1 = out[0]
        self._record(prob, u1, branch=branch, info={"newton_iters": out[1]})
        return prob, u1, tangent(prob, u1, w)

    def _past_waypoint(self, prob, u, d, target):
        """Where a step off a branch point (``_step_off``, up to BRANCH_OFFSETS[-1]
        scaled) has put the path past the waypoint it loads toward (d, target):
        the waypoint's state on that branch, its row in place of the step's, or u
        itself with status -1 where Newton cannot come back to it; None where u
        is short of the waypoint. A restart past its waypoint would never
        meet it: a 164.8 deg hinged arch, released to 7.5e-6 below its first
        branch point, stepped off it onto the symmetric branch to 8.1e-5 past the
        waypoint at tol 1e-9 and went on down to dy = -0.27, into tension, until
        it stalled."""
        if d * (target - u[-1]) >= 0.0:
            return None
        out = correct_at_control(prob, u, target, self.tol)
        if out is None:
            self.status = -1
            self.message = (f"{self.stall_message} A step off a branch point passed the "
                            f"waypoint {target:.6g}, and the corrector could not come back "
                            "to it on that branch.")
            return u
        while self.points and d * (target - self.points[-1]["_u"][-1]) < 0.0:
            self.points.pop()            # the step's row (of either model), past the waypoint
        w = out[0]
        self._record(prob, w, info={"newton_iters": out[1], **out[2]},
                     t=tangent(prob, w, np.eye(len(w))[-1] * d / prob.scale))
        return w

    def _jumped(self, prob, u, eng, before, st) -> bool:
        """Whether a located branch point on the full arch is a branch jump: the
        bordered determinant changed sign because the step landed on a nearby,
        nearly parallel branch (an imperfect bifurcation: an off-centre load near
        a sidesway point), not because J became singular. The step is then taken
        back, with a step a quarter of its length, up to JUMP_RETRIES times; a
        true branch point stays (its J is singular to the located accuracy)."""
        if prob.symmetric:
            return False      # the half arch's test is its antisymmetric Jacobian's own
        if singular_to(prob, u, self.tol):
            return False
        self._jumps += 1
        if self._jumps > JUMP_RETRIES:
            return False
        self.points.pop()                  # the row of the step that jumped
        eng.retreat(before, 0.25 * st.arclength)
        return True

    def _branch(self, prob, u, t_before, d):
        """Record a branch point at u; switch onto the bifurcating branch unless told not to.

        Returns (problem, point, tangent on the new branch or None, the end whose
        motion orients it or None). Where the sway would move a slipping end
        backwards, friction sticks that end first (``_sway_sticks``).
        """
        if prob.symmetric:
            v = prob.antisymmetric_mode(u)
            # deterministic choice between the two mirror-image branches:
            # the one whose load point moves toward +x (or, where it cannot move,
            # the one along which the right end's parameter q0 decreases)
            # (a held indenter's load point does not move: there v[3] is round-off,
            # which must not choose; a sway that moves it does so at O(1))
            key = v[3] if abs(v[3]) > MIRROR_KEY * np.linalg.norm(v) else -v[0]
            v = v if key >= 0 else -v
            self._event("branch_point", prob, u, symmetry="antisymmetric",
                        followed=self.follow)
            if self.follow == "symmetric":
                return prob, u, None, None
            full, uf = FullArch.from_half(prob, u)
            if prob.method == "collocation":        # the method asked for, on the full arch too
                full = FullArchCollocation.from_shooting(full, uf)
            self.models_used.append("FullArch")
            w = FullArch.antisymmetric_tangent(v) / full.scale
        else:
            w, sym = prob.bifurcation_mode(u, t_before)
            if sym == "none" and self._arrived_along_mode(prob, u, t_before, w):
                # the branch arrived on folds here (a pitchfork's vertex, met
                # along its mode): the other branch goes through the control, and
                # its two halves are no mirror images; as at a sway's return, the
                # run takes it the way the control goes. By the mirror key, a
                # round-off component (x_p's 5e-5 against the control's 0.1) chose:
                # a 165.3 deg hinged arch off centre, under a free indenter, went
                # round a closed loop back to the point, three times at tol 1e-6
                key = w[-1] * d
            else:
                # the half arch's choice, in the full arch's unknowns: a held
                # indenter's sway is keyed by the right end's parameter, which the
                # half arch's antisymmetric_tangent makes w[0] (both models of one
                # symmetric scene then take the same sway: with w[0] a 141.2 deg
                # arch on springs, held, lifted its right end on the half arch and
                # its left on the full)
                key = w[6] if abs(w[6]) > MIRROR_KEY else -w[0]
            w = w if key >= 0 else -w
            self._event("branch_point", prob, u, symmetry=sym, followed=self.follow)
            if self.follow == "symmetric":
                return prob, u, None, None
            full, uf = prob, u
        w = w / np.linalg.norm(w)
        stuck = self._sway_sticks(full, uf, w, d)
        if stuck is HELD:
            # friction holds the sway back: the run stays on the symmetric branch
            self.events[-1].update(followed="symmetric", held_by_friction=True)
            if prob.symmetric:
                self.models_used.pop()
            return prob, u, None, None
        if stuck is not None:
            return stuck
        if not full.symmetric and not getattr(full, "mirror_alike", True):
            # a scene with no mirror image of its own: where the sway comes back,
            # _rejoin_left knows the point by this
            self._left = self._left + (_BranchLeft(self._signature(full, uf), uf.copy(), w),)
        return (*self._clear_of_vertex(*self._step_off(
            full, uf, w, "Could not switch branch at the branch point.")), None)

    def _clear_of_vertex(self, prob, u, t):
        """The step off a branch point (prob, u, t), or a point further along the
        branch where the control's rate is clear of zero (RATE_EPS): which way the
        branch goes, with the loading or against it (a snap), is read from that
        rate's sign, and a path or a search starts from it. A pitchfork's sway
        leaves its vertex with no rate in the control, and where the vertex is
        flat to higher order the rate stays at round-off a step off: a 138.1 deg
        arch on springs under a free indenter, whose dy grows as the sway's
        amplitude to the fourth, had -4e-8 there at every tol. So it was taken
        for a snap, and at tol 1e-8 the search's first step met the rate's root
        as a fold at the vertex, rejoined the symmetric branch and followed it,
        unstable, to the substrate. Probed along t by corrector steps
        (VERTEX_PROBES); where none is clear, or an end's or a contact's event
        changes sign on the way (the probe does not locate it), the step off as
        it was."""
        if t is None or abs(t[-1]) > RATE_EPS:
            return prob, u, t
        guards = [e for e in self._end_events(prob) if not e.name.startswith("branch")]
        signs = [np.sign(e.fn(u, t)) for e in guards]
        for sigma in VERTEX_PROBES:
            out = newton(prob, u + sigma * t * prob.scale, t, self.tol)
            if out is None:
                break
            t1 = tangent(prob, out[0], t)
            if [np.sign(e.fn(out[0], t1)) for e in guards] != signs:
                break
            if abs(t1[-1]) > RATE_EPS:
                self._record(prob, out[0], info={"newton_iters": out[1]})
                return prob, out[0], t1
        return prob, u, t

    @staticmethod
    def _arrived_along_mode(prob, u, t_before, w) -> bool:
        """Whether a branch point of an asymmetric scene was reached along its
        mode, the kernel direction that leaves the control fixed: the branch
        arrived on folds in the control there (a pitchfork's sway at its
        vertex), and the other one, w, moves the control. Aligned as
        ``_at_branch_left`` reads a return (|mode . t| >= 0.5)."""
        if abs(w[-1]) <= MIRROR_KEY:
            return False          # the other branch does not move the control either
        mode = prob.control_free_mode(u)
        return mode is not None and abs(mode @ t_before) >= 0.5 * np.linalg.norm(t_before)

    def _sway_sticks(self, prob, u, w, d):
        """Where the sway w would carry a slipping end backwards while another slips
        on (an antisymmetric mode with both ends slipping the same way), friction
        stops that end: to move back it would need its friction turned round, a
        finite change of force. Stepping along the sway itself, as ``_step_off``
        does, would move it back by the step's length. Two paths obey friction:

        * the end stuck, the other slipping: it goes on through the point (its
          Jacobian is regular there), and is taken where the stuck end's margin
          grows along it the loading's way, as it does past a point where the
          symmetric state loses stability (an arch off centre by any amount
          takes it); a path that runs against the loading from the point is
          left to the friction rules, which find an unstable slip;
        * the symmetric branch, both ends slipping on: where the stuck end's
          margin would fall (the symmetric state regains its stability here),
          friction holds the sway back, and the run stays on it (``HELD``).

        Returns (problem, point, tangent, the slipping end), ``HELD``, or None
        where the sway obeys friction.
        """
        slipping = {e: slip_sign(prob.modes[e]) * self._rate(prob, u, w, f"dx_{e}")
                    for e in prob.ends if slip_sign(prob.modes[e])}
        back = [e for e, r in slipping.items() if r < 0]
        on = [e for e, r in slipping.items() if r > 0]
        if not back or not on:
            return None
        obs = prob.observe(u)
        stuck = prob.with_modes({e: "stuck" for e in back}, {e: obs[f"dx_{e}"] for e in back})
        hint = np.zeros(len(u))
        hint[-1] = d
        lead = on[0]
        t = self._oriented(stuck, u, hint / stuck.scale, lead, slip_sign(stuck.modes[lead]))
        out = (stuck, u, t, lead)
        if t[-1] * d > 0:
            # the stuck end's margin has a zero rate at the point itself: it is read
            # one step on, where it has a sign
            n_rows = len(self.points)
            p1, u1, t1 = self._step_off(stuck, u, t / np.linalg.norm(t),
                                        "Could not leave the branch point with the end stuck.")
            out = (p1, u1, t1, lead)
            if t1 is not None:
                t1 = t1 if t1[-1] * d > 0 else -t1
                if any(self._margin_rate(p1, t1, e)[prob.modes[e]] < -RATE_EPS * p1.f
                       for e in back):
                    del self.points[n_rows:]
                    return HELD
        for e in back:
            self._event("slip_to_stick", stuck, u, end=e, reason="would reverse in the sway")
        return out

    def _branch_point_on_half(self, half, uh):
        """The branch point of the half arch's symmetric branch next to uh (a
        rejoin's state, back on the half arch), located to tol by its
        antisymmetric determinant (``_branch_point_along``)."""
        if not getattr(half, "checks_sidesway", False):
            return None
        return self._branch_point_along(half, uh, half.antisymmetric_det)

    def _branch_point_on_full(self, full, u):
        """The same on the full arch, for a rejoin that stays there (a scene
        whose ends are alike only in their modes, or a run asked for on the full
        arch): the state u re-solved on the symmetric states, where the system is
        regular (``symmetry_rows``), and located by the determinant at fixed
        control (``state_det``). None where either fails."""
        if full.method != "shooting":
            if not isinstance(full, FullArchCollocation):
                return None
            # by shooting, the same unknowns: collocation's path met the point
            # only to the width of the event's zone (2.8e-7 in dy at tol 1e-8 on
            # an 85.2 deg hinged arch's release, 28 tol), and the row says its method
            full = recast(full, FullArch)
        try:
            out = newton_at_control(full, full.symmetrized(u / full.scale) * full.scale,
                                    u[-1], self.tol)
        except (FloatingPointError, ValueError, np.linalg.LinAlgError):
            return None
        if out is None or not full.is_mirror_symmetric(out[0], SYMMETRIC_STATE):
            return None
        return self._branch_point_along(full, out[0], full.state_det)

    def _branch_point_along(self, prob, u0, det):
        """The root of det (a determinant that changes sign at a branch point of
        the branch through u0) next to u0, located to tol: a secant on the
        control, each state solved at fixed control. None where the secant does
        not converge within 1e-2 of the control's scale (no branch point that
        near)."""
        lam_scale = prob.scale[-1]

        def det_at(lam):
            try:
                out = newton_at_control(prob, u0, lam, self.tol)
                return (None, None) if out is None else (out[0], det(out[0]))
            except (FloatingPointError, ValueError, np.linalg.LinAlgError):
                return None, None

        lam0, g0 = u0[-1], det(u0)
        lam1 = lam0 + 1e-6 * lam_scale
        v, g1 = det_at(lam1)
        for _ in range(30):
            if v is None or g1 == g0:
                return None
            lam2 = lam1 - g1 * (lam1 - lam0) / (g1 - g0)
            if abs(lam2 - u0[-1]) > 1e-2 * lam_scale:
                return None
            lam0, g0 = lam1, g1
            lam1 = lam2
            v, g1 = det_at(lam1)
            if v is not None and abs(lam1 - lam0) <= 0.1 * self.tol * lam_scale:
                return v
        return None

    def _at_sway_vertex(self, prob, u, t_before) -> bool:
        """Whether u, reached along t_before, is a sidesway branch back at its
        branch point: a mirror-symmetric state met along the sway mode."""
        # The point sits off the symmetric states by the error of its location:
        # the full arch's halves are shot separately, and their integration error
        # unfolds the pitchfork by O(sqrt(error)) (7e-6 at tol 1e-8); near the
        # point J is singular, and at a tight tol Newton fails there, so the
        # located point can be as far as that failure's width (5e-4 at tol 1e-9).
        # A fold of a sidesway branch of its own would be O(1) away.
        return (not prob.symmetric and hasattr(prob, "is_mirror_symmetric")
                and prob.is_mirror_symmetric(u, VERTEX_EPS)
                and prob.antisymmetric_part(t_before) >= 0.5)

    @staticmethod
    def _signature(prob, u) -> tuple:
        """What a state's model must share with a branch point's for the two to be
        compared: its kind, its ends' modes and its unknowns' number."""
        return type(prob).__name__, tuple(sorted(prob.modes.items())), len(u)

    def _at_branch_left(self, prob, u, t_before):
        """The branch point of an asymmetric scene (``_BranchLeft``) that u, reached
        along t_before, is back at: u within VERTEX_EPS of it (scaled), met along
        the mode the run left it by; or None. Such a scene can still have a
        pitchfork: under a free indenter, which holds nothing sideways, a hinge
        and a spring of stiffness k are the shape's problem of two springs of 2k,
        up to a rigid slide (only the ends' series compliance enters). Its sway
        comes back to the point as a fold in the control, as a symmetric scene's
        does, and whether the fold or the determinant is located first there is
        the tol's: a 154.2 deg arch, hinged and on a spring, released along its
        sway, snapped from the fold at tol 1e-6 and rejoined at 1e-9.

        Returns the direction of the branch left there at u (the kernel direction
        off the sway, scaled, unit, and its symmetry), or None."""
        if not self._left or not hasattr(prob, "bifurcation_mode"):
            return None
        sig = self._signature(prob, u)
        if not any(b.signature == sig
                   and np.max(np.abs((u - b.u) / prob.scale)) <= VERTEX_EPS
                   and abs(b.mode @ t_before) >= 0.5 * np.linalg.norm(t_before)
                   for b in self._left):
            return None
        w, sym = prob.bifurcation_mode(u, t_before)
        # a branch left that does not move the control has no side to rejoin it on
        return (w, sym) if abs(w[-1]) > MIRROR_KEY else None

    def _rejoin_left(self, prob, u, d, t_before, during=None):
        """At a fold, a limit point or a branch point where a sway of an asymmetric
        scene comes back to its branch point (``_at_branch_left``): step onto the
        branch the run left there, the way the control d goes. Below a pitchfork
        the sway does not exist; past a transcritical point the branch left is
        the stable one again. Going on along the sway instead, the path would
        snap from the fold, or step off the determinant's root by its mirror
        key, not by the loading. Returns (problem, point, tangent), or None where
        u is no such point."""
        left = self._at_branch_left(prob, u, t_before)
        if left is None:
            return None
        w, sym = left
        w = w if w[-1] * d > 0 else -w
        self._event("branch_point", prob, u, symmetry=sym, followed="original", rejoined=True,
                    **({"during": during} if during else {}))
        return self._step_off(prob, u, w, "Could not step back onto the branch left at the "
                                          "branch point.",
                              branch="unstable" if during else "stable")

    def _back_at_branch(self, prob, u, t_before) -> bool:
        """Whether u is a sway back at its branch point, of a symmetric scene
        (``_at_sway_vertex``) or of an asymmetric one (``_at_branch_left``)."""
        return (self._at_sway_vertex(prob, u, t_before)
                or self._at_branch_left(prob, u, t_before) is not None)

    def _relocate_rejoin(self, ev, prob, at, t, rows, met, during):
        """A rejoin's event moved to the branch point ``at`` on prob's symmetric
        branch (t: a tangent there to orient by), and the path's row of the
        point met along the sway (rows[met], None: none) replaced by its row:
        the point met can lie on the symmetric branch's unstable side of it."""
        ev.update(self._event_state(prob, at))
        ev.pop("located_within", None)
        if met is not None:
            self._record(prob, at, branch="stable" if during is None else "unstable",
                         t=tangent(prob, at, t))
            rows[met] = rows.pop()

    def _sway_unstable(self, prob, u) -> bool:
        """Whether the symmetric state u is unstable to sidesway by the sign of
        its antisymmetric determinant against the stress-free arch's
        (``HalfArch.sway_stable``): the half arch's own state, or the full arch's
        mirror-symmetric one (to 100 tol) as a half arch. False where the test has
        no answer (a geometry or mode the stress-free arch has not, an asymmetric
        state)."""
        if prob.symmetric:
            half, uh = prob, u
        else:
            back = (prob.to_half(u, None, max(1e-6, 100 * self.tol))
                    if hasattr(prob, "to_half") else None)
            if back is None:
                return False
            half, uh = back[:2]
        return getattr(half, "sway_stable", lambda v: None)(uh) is False

    def _rejoin_symmetric(self, prob, u, d, t_before, during=None):
        """At a fold reached along a sidesway branch: step onto the symmetric
        branch through the same point, the way the control d goes (on an
        asymmetric scene, onto the branch left there: ``_rejoin_left``).

        Returns (problem, point, tangent) on the symmetric branch, or None when the
        fold is not such a point: a fold of the symmetric branch itself (a snap-back)
        is reached along a symmetric tangent, a sidesway pitchfork along the mode.
        ``during = "snap"``: met by a snap's search, whose path it records as such.
        """
        if not self._at_sway_vertex(prob, u, t_before):
            return self._rejoin_left(prob, u, d, t_before, during)
        # the path's row of the point met: the last one recorded (the step's)
        rows = self.points if during is None else self.unstable[-1]
        met = len(rows) - 1 if rows and np.array_equal(rows[-1]["_u"], u) else None
        w = prob.symmetric_mode(u)
        w = w if w[-1] * d > 0 else -w
        ev = self._event("branch_point", prob, u, symmetry="antisymmetric",
                         followed="symmetric", rejoined=True,
                         **({"during": during} if during else {}))
        prob, u, t = self._step_off(prob, u, w, "Could not step back onto the symmetric "
                                                "branch at the branch point.",
                                    branch="unstable" if during else "stable")
        back = prob.to_half(u, t, VERTEX_EPS) \
            if t is not None and self.models_used[0] == "HalfArch" else None
        if back is not None:
            # the half arch's own state: the step's point is symmetric only to
            # the accuracy of the branch point's location
            half, uh, th = back
            out = newton(half, uh, th, self.tol)
            back = None if out is None else (half, out[0], tangent(half, out[0], th))
        if back is None:
            at = self._branch_point_on_full(prob, u) if t is not None else None
            if at is not None:
                # as on the half arch (below), but the run goes on on the full arch
                self._relocate_rejoin(ev, prob, at, t, rows, met, during)
            return prob, u, t
        at = self._branch_point_on_half(back[0], back[1])
        if at is not None:
            # the event is the symmetric branch's branch point, where the sway
            # left it: the point met along the sway is that only to the width of
            # the located event's zone, which round-off can open (a 167.1 deg
            # arch's return, found by the determinant where the step crossed the
            # vertex onto the symmetric branch, lay 1.1e-7 past it in dy at tol
            # 1e-9 with one CPU's BLAS kernels)
            self._relocate_rejoin(ev, back[0], at, back[2], rows, met, during)
        # A run that began on the half arch goes on there: on the full arch the
        # symmetric branch's Jacobian is singular at each branch point, and near
        # one Newton cannot reach a tight tol (noise amplified along the sway),
        # so the next branch point would be located only to that zone's width;
        # the half arch's is regular, and its antisymmetric test locates it to tol.
        self.models_used.append("HalfArch")
        return back
