"""A full arch whose one tip rests on the other end's rolled tail.

On a deep arch folding asymmetrically (a sidesway branch) both ends roll on
the substrate, and their curled tails come together off the axis. The first
touch is generically a tip on the other arm (self_gap.py). Where the
*toucher*'s tip lands on the *other* end's rolled tail, between its rolling
contact and its tip, this model holds it there: the two push on each other
with a frictionless force N >= 0 along the tail's normal, and the contact
point may slide along the tail. The protocol uses it at the touch, to decide
whether the contact can hold (the push grows along the loading) or must
release (contact_rules.py, ``_touch_or_release``), and follows it on where it
holds, to the first of its margins (``contact_margins``): the push returning
to zero, the contact point sliding off the tail at either end, and the
toucher's rod behind its tip turning onto the tail. Four pieces of rod carry
force:

* the toucher's tail, from its tip (moment-free: kappa = phi, angle
  ``theta_tip``) under the push N n, to its rolling contact, where
  theta = pi;
* the toucher's loaded segment, from that contact (theta = pi, the tail's
  curvature there) under N n plus the substrate's force, to the load point;
* the other's tail between its rolling contact and the contact point, a
  distance ``tau`` along it, shot from the contact point (kappa = phi, since
  the tail beyond is stress-free again; angle ``theta_t``) under -N n, to its
  rolling contact, where theta = pi;
* the other's loaded segment, as the toucher's.

Unknowns ``u = (s_R, fx_R, fy_R, s_L, fx_L, fy_L, x_p, theta_tip, N, theta_t,
tau, lam)``: those of the rolling full arch (full_arch.py), with the four of
the contact before the control. The four equations added: theta = pi at
both rolling contacts, and the tip on the contact point (x and y).

The Jacobian is the chain rule through the four shots, each quantity carried
with its gradient (jets.py): four shots per evaluation, where central
differences took 25 evaluations of four.
"""
from __future__ import annotations

import numpy as np

from . import jets
from .arch import Segment, recast, rolled_substrate_gap, smallest, with_dips
from .full_arch import ENDS, FullArch
from .self_gap import Arm, arms_gap
from .supports import other_end

IDX = {"right": 0, "left": 3}
# The toucher's rod within this arc length of its tip is left out of the self gap:
# it meets the other's tail at the held contact by construction. A crossing there
# needs the rod behind the tip to turn onto the tail first, which the contact's
# angle margin (``contact_margins``) sees; elsewhere a curvature of order
# 1/S_TIP ~ 20, against the tails' ~phi, would be needed.
S_TIP = 0.05


def arcs_from_load(full, where) -> dict:
    """Each end's arc length from the load point to a located self contact's point
    on that arm (``where["s"]``: the two points, from the centre)."""
    return {"right": where["s"][1] - full.s_e, "left": full.s_e - where["s"][0]}


def at_tip(full, s_from, end) -> bool:
    """Whether a located contact ``s_from`` (the arc length from the load point) is
    the end's tip: to the location's accuracy, 100 tol (not below 1e-6). At a
    grazing angle the contact is located a little past the touch, and its foot
    lies behind the tip by the overlap over the angle (4e-6 at tol 1e-6 and 1 deg)."""
    return abs(s_from - full.seg[end].length) <= max(1e-6, 100 * full.tol)


def side_before(full, u_before, toucher, other, n=4001) -> float:
    """The side of the other arm (along its left normal, the arm toward its tip)
    that the toucher's tip is on at ``u_before``, a state of ``full`` short of the
    touch: at the arm's point nearest the tip then, on dense shapes (the chords'
    sagitta ~1e-8). Not against the touch's own point: where the arm comes onto
    a tip that hardly moves, the tip is at that point before the touch too, and
    its offset along the normal there is round-off's (a 155.7 deg friction
    arch's left tip, with the right arm 4e-6 from it 1e-4 before the touch, lay
    within 4e-8 of the touch's point, 1.7e-10 off its tangent at tol 1e-6 on one
    side and 2e-8 at 1e-9 on the other: held on the wrong side its push fell,
    and the run stopped)."""
    seg = full._segments(u_before, n)
    tip = np.array([seg[toucher][2][-1], seg[toucher][3][-1]])
    pts = np.column_stack([seg[other][2], seg[other][3]])
    a, ab = pts[:-1], np.diff(pts, axis=0)
    w = np.clip(((tip - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-300), 0.0, 1.0)
    feet = a + w[:, None] * ab
    k = int(np.argmin(np.linalg.norm(tip - feet, axis=1)))
    t = ab[k] / np.linalg.norm(ab[k])
    return 1.0 if (tip - feet[k]) @ np.array([-t[1], t[0]]) > 0 else -1.0


def _tangent(end, theta):
    """The arm's unit tangent (toward its tip) in substrate coordinates, from the
    angle in the end's frame (the left frame is mirrored); of a jet (jets.py), jets."""
    c, s = ((jets.cos(theta), jets.sin(theta)) if isinstance(theta, jets.Jet)
            else (np.cos(theta), np.sin(theta)))
    return np.array([c if end == "right" else -c, -s])


def _to_frame(end, F):
    return np.array([F[0], F[1]]) if end == "right" else np.array([-F[0], F[1]])


class FullArchTipOnTail(FullArch):
    rolling_ends = frozenset(ENDS)
    toucher = "right"
    side = 1.0           # the side of the other's tail (along its left normal) the tip is on
    TOUCH = "tip on tail"       # the events' "ends"
    MARGINS = ("push", "tail_tip", "tail_contact", "angle")      # contact_margins' keys

    @property
    def contact_name(self) -> str:
        """What the toucher's tip is held on, for the run's messages."""
        return f"the {self.other} end's tail"

    @property
    def other(self):
        return other_end(self.toucher)

    @property
    def symmetric_scene(self) -> bool:
        return False     # a tip on a tail is never the mirror image of itself

    @property
    def mirror_alike(self) -> bool:
        return False

    def for_large_forces(self, u):
        return None      # each of its four pieces of rod is shot whole

    def _rescale(self):
        f, fh, a, ang = self.f, self.fh, self.a, self.ang
        self.scale = np.array([ang, fh, f, ang, fh, f, a, ang, fh, ang, a, self.lam_scale])
        self.residual_scale = np.array([
            ang, 1.0, a, self.lam_scale, self.horizontal_scale("right"),
            self.horizontal_scale("left"), self.indenter_scale,
            ang, ang, a, a])

    # -- the transitions -----------------------------------------------------------
    @classmethod
    def start(cls, full, u, where, u_before):
        """At a located self contact of a rolling full arch: the touching model and
        its unknowns (N = 0), or None where the contact is not a tip on the other's
        rolled tail. ``u_before`` is a state of ``full`` just before the touch: the
        side the tip came from is the side it rests on."""
        if set(full.rolling_ends) != set(ENDS) or isinstance(full, cls) \
                or getattr(full, "spring_tails", ()):     # its tails are force-free
            return None
        if full.pieces > 1:         # this model shoots each piece of rod whole
            _, u_before = full.with_pieces(u_before, 1)
            full, u = full.with_pieces(u, 1)
        s_from = arcs_from_load(full, where)
        for toucher, other in (("right", "left"), ("left", "right")):
            ln_t, ln_o = full.seg[toucher].length, full.seg[other].length
            s_c = float(u[IDX[other]])
            if at_tip(full, s_from[toucher], toucher) and s_c < s_from[other] < ln_o:
                tau = s_from[other] - s_c
                new = recast(full, cls, toucher=toucher)
                th_tip = np.pi + full.phi * (ln_t - float(u[IDX[toucher]]))
                th_t = np.pi + full.phi * tau
                v = np.concatenate([u[:7], [th_tip, 0.0, th_t, tau], u[7:8]])
                new.side = side_before(full, u_before, toucher, other)
                return new, v
        return None

    @classmethod
    def at_tips(cls, full, u, toucher, side):
        """Where the tips of a rolling full arch meet (the touching tips of the half
        arch, ends_touching.py, at N = 0): this model with the toucher's tip on the
        very tip of the other's tail (tau its whole length) on ``side`` of it."""
        if full.pieces > 1:
            full, u = full.with_pieces(u, 1)
        new = recast(full, cls, toucher=toucher, side=side)
        other = new.other
        tau = full.seg[other].length - float(u[IDX[other]])
        th_tip = np.pi + full.phi * (full.seg[toucher].length - float(u[IDX[toucher]]))
        v = np.concatenate([u[:7], [th_tip, 0.0, np.pi + full.phi * tau, tau], u[7:8]])
        return new, v

    # -- the mechanics -------------------------------------------------------------
    def _normal(self, theta):
        """The unit normal of the other's rod at the contact, toward the side the tip
        rests on (substrate coordinates), from the rod's angle there (its own frame)."""
        t = _tangent(self.other, theta)
        return self.side * np.array([-t[1], t[0]])

    def _push(self, U):
        """The contact's force on the toucher's tip, substrate coordinates: jets
        (jets.py) of u's jets ``U``."""
        n = self._normal(U[9])
        return np.array([U[8] * n[0], U[8] * n[1]])

    def _tail_piece(self, end, U):
        """The end's loaded tail piece: the force on it (in the end's frame), its
        start angle and its length, as jets. The toucher's runs from its tip, the
        other's from the contact point."""
        F = self._push(U)
        if end == self.toucher:
            return _to_frame(end, F), U[7], self.seg[end].length - U[IDX[end]]
        return _to_frame(end, -F), U[9], U[10]

    def _shots(self, U, rtol, method):
        """Per end, the jets of its tail's and loaded segment's start states."""
        out = {}
        for end in ENDS:
            k = IDX[end]
            Ff, th0, ln_tail = self._tail_piece(end, U)
            sup = self.supports[end]
            tail = jets.shoot(self, Segment(self.phi, float(ln_tail), sup),
                              [th0, Ff[0], Ff[1]], rtol, method, length=ln_tail)
            load = jets.shoot(self, Segment(self.phi, float(U[k]), sup, free="kappa",
                                            theta_end=np.pi),
                              [tail[1], Ff[0] + U[k + 1], Ff[1] + U[k + 2]], rtol, method,
                              length=U[k])
            out[end] = (tail, load)
        return out

    def _rolled_off_jet(self, end, U):
        k = IDX[end]
        return U[k] - self.seg[end].length if self._anchored(end) else 0.0

    def _jets(self, u, rtol, method):
        """The observables as jets in u (jets.py): each piece shot once."""
        U = jets.variables(u)
        shots = self._shots(U, rtol, method)
        R, L = shots["right"][1], shots["left"][1]
        x_p = U[6]
        x_c = {"right": x_p - R[2], "left": x_p + L[2]}
        pos = {}
        for end in ENDS:
            d = shots[end][0]      # the piece's far end (the rolling contact) minus its start
            pos[end] = np.array([x_c[end] - d[2] if end == "right" else x_c[end] + d[2], -d[3]])
        gap = pos[self.toucher] - pos[self.other]
        obs = {"theta_R0": R[0], "theta_L0": L[0], "kappa_R0": R[1], "kappa_L0": L[1],
               "z_R": R[3], "z_L": L[3], "fx_right": U[1], "fy_right": U[2],
               "fx_left": U[4], "fy_left": U[5],
               "dx_right": x_c["right"] - self.x0 + self._rolled_off_jet("right", U),
               "dx_left": -x_c["left"] - self.x0 + self._rolled_off_jet("left", U),
               "dy": self.z_p0 - R[3], "P": U[2] + U[5], "lam": U[11], "x_p": x_p,
               "Q": U[4] - U[1], "N_contact": U[8],
               "theta_c_toucher": shots[self.toucher][0][0],
               "theta_c_other": shots[self.other][0][0],
               "gap_x": gap[0], "gap_y": gap[1],
               "x_t": pos[self.other][0], "y_t": pos[self.other][1]}
        for end in ENDS:
            obs[f"theta_end_{end}"] = np.pi
            obs[f"kappa_end_{end}"] = self.phi
            obs[f"s_contact_{end}"] = U[IDX[end]]
        return obs

    def _values(self, u, rtol, method):
        return jets.values(self._jets(u, rtol, method))

    def _evaluate(self, u, rtol, method=None):
        """Observables and their gradients by the chain rule through the shots
        (jets.py); the re-check's shots carry no derivative, so its gradients are NaN."""
        obs = self._jets(u, rtol, method)
        return jets.values(obs), jets.gradients(obs, len(u))

    def _equations(self, obs, g):
        rows = super()._equations(obs, g)
        return rows + [(obs["theta_c_toucher"] - np.pi, g["theta_c_toucher"]),
                       (obs["theta_c_other"] - np.pi, g["theta_c_other"]),
                       (obs["gap_x"], g["gap_x"]), (obs["gap_y"], g["gap_y"])]

    def _contact_point(self, u):
        """The contact point on the other's tail and the tail's tangent there."""
        obs = self._values(u, self.rtol, None)
        return np.array([obs["x_t"], obs["y_t"]]), _tangent(self.other, float(u[9]))

    # -- shapes, gaps, energy ----------------------------------------------------------
    def _pieces(self, u, n, rtol=None):
        """Per end: (s, theta, kappa, x, z) from the load point to the tip, in
        substrate coordinates."""
        rtol = rtol or max(self.rtol, 1e-10)
        obs = self._values(u, self.rtol, None)
        U = jets.variables(u)
        out = {}
        for end in ENDS:
            k = IDX[end]
            sign = 1.0 if end == "right" else -1.0
            Ff, th0, ln_tail = self._tail_piece(end, U)
            Ff, th0, ln_tail = [float(f) for f in Ff], float(th0), float(ln_tail)
            sup, s_c, ln = self.supports[end], float(u[k]), self.seg[end].length
            nt = max(5, 2 * int(n * ln_tail / 2) + 3)
            st, tht, kat, xt, zt = Segment(self.phi, ln_tail, sup).shape(
                [th0, Ff[0], Ff[1]], rtol, nt, self.shots)
            nl = max(5, 2 * int(n * s_c / 2) + 1)
            sl, thl, kal, xl, zl = Segment(self.phi, s_c, sup, free="kappa",
                                           theta_end=np.pi).shape(
                [kat[0], Ff[0] + u[k + 1], Ff[1] + u[k + 2]], rtol, nl, self.shots)
            x_end = self.x0 + obs[f"dx_{end}"] - self._rolled_off(end, u)   # the contact
            s = np.concatenate([sl, s_c + st[1:]])
            th = np.concatenate([thl, tht[1:]])
            ka = np.concatenate([kal, kat[1:]])
            x = np.concatenate([x_end + xl, x_end + xt[1:] - xt[0]])
            z = np.concatenate([zl, zt[1:] - zt[0]])
            if end == self.other:       # the stress-free rest of the tail, beyond
                rest = ln - s_c - ln_tail
                sig = np.linspace(0.0, rest, max(3, int(n * rest) + 2))[1:]
                th_r = th[-1] + self.phi * sig
                s = np.concatenate([s, s[-1] + sig])
                x = np.concatenate([x, x[-1] + (np.sin(th_r) - np.sin(th[-1])) / self.phi])
                z = np.concatenate([z, z[-1] + (np.cos(th_r) - np.cos(th[-1])) / self.phi])
                th = np.concatenate([th, th_r])
                ka = np.concatenate([ka, np.full(len(sig), self.phi)])
            out[end] = (s, th, ka, sign * x, z)
        return out

    def _segments(self, u, n, rtol=None):
        return {e: (s, th, x, z) for e, (s, th, _, x, z) in self._pieces(u, n, rtol).items()}

    def energy(self, u, n: int = 401) -> float:
        from .half_arch import _simpson
        e = 0.0
        for end, (s, _, ka, _, _) in self._pieces(u, n, max(self.rtol, 1e-12)).items():
            # Simpson on each loaded piece (equally spaced samples, an odd number
            # each); the other's tail beyond the contact is stress-free
            s_c = float(u[IDX[end]])
            s_end = self.seg[end].length if end == self.toucher else s_c + float(u[10])
            for lo, hi in ((0.0, s_c), (s_c, s_end)):
                sel = (s >= lo - 1e-12) & (s <= hi + 1e-12)
                e += 0.5 * _simpson((ka[sel] - self.phi) ** 2, s[sel])
        return float(e)

    # -- the contact's margins, the gaps -------------------------------------------------
    def contact_margins(self, u) -> dict:
        """What must stay >= 0 while the tip is held on the tail (each an event of
        the run, contact_rules.py): ``push``, the contact force N; ``tail_tip`` and
        ``tail_contact``, the contact point's arc distance from the other's tip and
        from its rolling contact; ``angle``, the sine of the angle between the
        toucher's rod behind its tip and the tail, on the side the tip rests on
        (zero where that rod comes to lie along the tail)."""
        k_o = IDX[self.other]
        tau = float(u[10])
        t_tip = _tangent(self.toucher, float(u[7]))
        return {"push": float(u[8]),
                "tail_tip": self.seg[self.other].length - float(u[k_o]) - tau,
                "tail_contact": tau, "angle": float(-(t_tip @ self._normal(float(u[9]))))}

    def released(self, u):
        """At N = 0: the free rolling full arch in the same state (the tip leaves the tail)."""
        free = recast(self, FullArch, rolling_ends=frozenset(ENDS))
        for key in ("toucher", "side"):
            free.__dict__.pop(key, None)
        return free, np.concatenate([u[:7], u[11:12]])

    def _gaps(self, u, n):
        """``substrate``: on each arm, the clearance of a rod tangent to the substrate at
        its rolling contact (the tails carry the push, so they are checked too), or of
        one standing on its end; ``self``: the gap between the arms (self_gap.py) with
        the toucher's rod within S_TIP of its tip left out, the held contact being
        there."""
        pieces = self._segments(u, n)
        best, arms = None, {}
        for end, (s, th, x, z) in pieces.items():
            sign = 1.0 if end == "right" else -1.0
            keep = s <= self.seg[end].length - S_TIP if end == self.toucher else s >= 0
            arms[end] = Arm(s[keep], x[keep], z[keep], (sign * np.cos(th))[keep],
                            (-np.sin(th))[keep])
            s, th, x, z = with_dips(s, th, x, z)
            if end in self.rolling_ends:
                gz, on = rolled_substrate_gap(s, z, float(u[IDX[end]]), self.phi), slice(None)
            else:
                # the other end as on the free arch: standing on its tip, lifted, or a
                # pressed hinge, whose clearance tends to kappa/2 there, not to
                # sin(theta_end) = 0 (whose round-off stopped a 166.0 deg arch where
                # its sign fell)
                gz, on = self._arm_substrate_gap(end, u, s, th, z)
            here = smallest(gz, self.s_e + sign * s[on], x[on], z[on])
            if best is None or here[0] < best[0]:
                best = here
        return {"self": arms_gap(arms["left"], arms["right"], self.s_e), "substrate": best}

    def _contact_arc(self, u) -> float:
        """The contact point's arc length along the other arm, from the load point."""
        return float(u[IDX[self.other]]) + float(u[10])

    def held_where(self, u) -> dict:
        """The held contact: the toucher's tip and the point of the other's rod it
        rests on, as arc lengths from the centre, and the point."""
        pt, _ = self._contact_point(u)
        s_o = self._contact_arc(u)
        s_t = self.seg[self.toucher].length
        s = {"right": self.s_e + (s_t if self.toucher == "right" else s_o),
             "left": self.s_e - (s_t if self.toucher == "left" else s_o)}
        return {"s": [float(s["left"]), float(s["right"])], "x": float(pt[0]),
                "y": float(pt[1])}

    def as_collocation(self, u):   # pragma: no cover - guarded by the protocol
        raise ValueError("collocation does not follow a tip on a tail")
