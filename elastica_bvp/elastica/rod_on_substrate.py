"""A full arch whose rod touches the substrate between an end and the load point.

A clamped arch pushed hard bends the rod beside its clamp down to the
substrate, outside the clamp; a hinged arch that sways sideways lays one arm
down on it. The first touch of a smooth rod with the flat substrate, away from
its ends and the load point, is tangential: there theta = pi in the end's frame
and z = 0. This model holds the rod there with a frictionless point force
N >= 0, vertical, and lets the contact point roll along the rod. The substrate
beside an end is taken frictionless: a clamp or a hinge has no friction
coefficient of its own, and a frictionless or spring end's substrate has none.
(A friction end's arm is not held here: its contact would need a friction law
of its own.) Two pieces of rod carry force on the touching arm:

* the *end piece*, from the end (under the end's own support: a clamp's angle
  fixed and its curvature the unknown, a moment-free end's angle the unknown)
  under the end's reaction (f_x, f_y), to the contact at arc length s_c from
  the load point, where theta = theta_c and z = 0 (two equations, ``cut_<i>``);
* the *loaded segment*, from the contact (theta = theta_c, the end piece's
  curvature there, continuous: a point force carries no moment) under
  (f_x, f_y + N), to the load point.

theta_c is the multiple of pi the rod's angle has at the touch (``touch_angles``):
pi where the rod runs outward along the substrate (beside a clamp), 0 or 2 pi
where it runs inward (a swayed arm laid down toward the centre). The rod rises
on both sides as z'' = -kappa cos(theta_c).

Unknowns: the full arch's (full_arch.py, one piece per end), with (s_c, N) of
each touching end before the control (the right end's first). f_y stays the
end's own reaction, so the end's support condition and its friction cone (for
the other end) read what they read on the free arch; the load P is the sum of
the ends' reactions and the contacts' pushes. The end's dx is its own (the
end piece is shot from it). The Jacobian is the chain rule through the two
shots (jets.py).

Observables per touching end: ``N_substrate_<end>``, the push, and
``s_substrate_<end>``, the contact's arc position from the centre (positive
toward the right end, as the events' ``where``). ``contact_margins`` are what
must stay positive: the push (its zero releases the rod, ``substrate_release``),
and the contact's room on the rod toward the load point and toward the end.
"""
from __future__ import annotations

import numpy as np

from . import jets
from .arch import Segment, recast
from .full_arch import FullArch
from .half_arch import _simpson
from .tip_on_tail import IDX
# The supports whose substrate this model can hold the rod on (frictionless there)
HOLDS_ON = ("clamped", "pinned", "frictionless", "spring")
# and the arms it finds touching: a friction end's too, which it does not hold
TOUCHING = HOLDS_ON + ("friction",)
# Newton on the touch (N = 0 held): at most this many iterations, to a scaled
# residual of tol (the first continuation step corrects to tol/10 from there)
TOUCH_ITERATIONS = 30


class FullArchRodOnSubstrate(FullArch):
    substrate_contacts = frozenset()
    touch_angles = {}       # end -> theta_c, the rod's angle at its contact (a multiple of pi)

    # -- the unknowns ------------------------------------------------------------------
    def _contacts(self):
        """The touching ends in the order of their (s_c, N) unknowns."""
        return [e for e in ("right", "left") if e in self.substrate_contacts]

    def _contact_index(self, end) -> int:
        return 7 + 2 * self._contacts().index(end)

    def _rescale(self):
        super()._rescale()
        self._extra_scales(self.substrate_contacts, [self.ang, max(self.f, self.force_scale)],
                           [self.ang, self.a])

    def for_large_forces(self, u):
        return None      # each of its pieces of rod is shot whole

    def _cut_slices(self):
        """The paired unknowns beyond the ends' own: both contacts' (s_c, N)."""
        return self._paired_slices(self.substrate_contacts, 2)

    def is_mirror_symmetric(self, u, eps: float) -> bool:
        return len(self.substrate_contacts) != 1 and super().is_mirror_symmetric(u, eps)

    # -- what it may do besides ----------------------------------------------------------
    def can_roll(self, end) -> bool:
        """The other end may roll or unroll as on the free arch, but for a spring's,
        whose roll loads its tail (a geometry of its own, spring_tail.py)."""
        return (end not in self.substrate_contacts and self.supports[end].kind != "spring"
                and super().can_roll(end))

    def can_press(self, end) -> bool:
        return end not in self.substrate_contacts and super().can_press(end)

    def can_lift(self, end) -> bool:
        return False

    _NO_LIFT = ("The model does not follow an end off the substrate while an arm's rod "
                "rests on it.")

    # -- the transitions ---------------------------------------------------------------
    @classmethod
    def touching_end(cls, full, where):
        """The end whose arm the located substrate contact ``where`` is on, if it
        touches there as this model holds it: strictly between the load point and
        the end, the end standing on its own support (not rolled, pressed, lying or
        lifted). Else None. (Only a frictionless substrate is held, HOLDS_ON: a
        friction end's arm is found, and refused by the contact rules.)"""
        if full.symmetric or full.spring_tails:
            return None
        s = float(where["s"])
        end = "right" if s > full.s_e else "left"
        sigma = abs(s - full.s_e)
        length = full.seg[end].length
        margin = max(1e-3, 100 * full.tol)
        if (end in full.substrate_contacts or end in full.rolling_ends
                or end in full.pressed_ends or full.modes[end] == "lifted"
                or full.supports[end].kind not in TOUCHING
                or not margin < sigma < length - margin or full.method != "shooting"):
            return None
        return end

    @classmethod
    def start(cls, full, u, touches):
        """The arch ``full`` (a full arch, or this model) with its rod held on the
        substrate at the located contacts ``touches`` {end: arc length from the
        load point}, at their touch (N = 0): the model and its unknowns, corrected
        onto the touch itself (the sampled contact is located between samples), or
        None where Newton does not reach it."""
        if full.pieces > 1:            # this model shoots each piece of rod whole
            full, u = full.with_pieces(u, 1)
        ends = set(full.substrate_contacts) | set(touches)
        angles = dict(getattr(full, "touch_angles", {}))
        for end, sigma in touches.items():
            s, th = full._segments(u, 241)[end][:2]
            angles[end] = np.pi * round(float(np.interp(sigma, s, th)) / np.pi)
        new = recast(full, cls, substrate_contacts=frozenset(ends), touch_angles=angles)
        old = {e: u[full._contact_index(e):full._contact_index(e) + 2]
               for e in full.substrate_contacts}
        extra = [v for e in new._contacts()
                 for v in (old[e] if e in old else (touches[e], 0.0))]
        v = np.concatenate([np.asarray(u[:7], dtype=float), extra, [float(u[-1])]])
        v = new._touch(v, list(touches))
        return None if v is None else (new, v)

    def _touch(self, v, ends):
        """Newton onto the touch of ``ends`` (their pushes held at 0), from v: the
        touch's own point, or None. The contacts' two equations each fix s_c and,
        with the control free, where the touch is; a symmetric pair touches at
        once, so the system is consistent but not square (least squares)."""
        fixed = [self._contact_index(e) + 1 for e in ends]
        free = [i for i in range(len(v)) if i not in fixed]
        w = np.array(v, dtype=float)
        for e in ends:
            w[self._contact_index(e) + 1] = 0.0
        worst = np.inf
        for _ in range(TOUCH_ITERATIONS):
            if not all(0.0 < m for k, m in self.contact_margins(w).items()
                       if not k.startswith("release")):
                return None         # the contact point left the rod's span
            try:
                G, J = self.residual_jacobian(w)
            except (ValueError, FloatingPointError, np.linalg.LinAlgError):
                return None
            r = G / self.residual_scale
            size = float(np.max(np.abs(r)))
            if not np.isfinite(size) or size > 2.0 * worst:
                return None         # diverging: no touch near the located point
            if size <= self.tol:
                return w
            worst = min(worst, size)
            A = (J / self.residual_scale[:, None])[:, free] * self.scale[free]
            step = np.linalg.lstsq(A, -r, rcond=None)[0]
            if not np.all(np.isfinite(step)):
                return None
            w[free] += step * self.scale[free]
        return None

    def released(self, u, end):
        """At the end's push N = 0: its rod free of the substrate again, the same state."""
        rest = self.substrate_contacts - {end}
        keep = [i for e in self._contacts() if e != end
                for i in (self._contact_index(e), self._contact_index(e) + 1)]
        v = np.concatenate([np.asarray(u[:7], dtype=float), np.asarray(u, dtype=float)[keep],
                            [float(u[-1])]])
        if rest:
            return recast(self, type(self), substrate_contacts=rest,
                          touch_angles={e: self.touch_angles[e] for e in rest}), v
        new = recast(self, FullArch)
        new.__dict__.pop("substrate_contacts", None)
        new.__dict__.pop("touch_angles", None)
        return new, v

    def contact_margins(self, u) -> dict:
        """What must stay > 0 while each rod is held: ``release:<end>`` its push,
        ``load:<end>`` the contact's room toward the load point, ``end:<end>`` toward
        the end."""
        out = {}
        for end in self._contacts():
            j = self._contact_index(end)
            s_c = float(u[j])
            out[f"release:{end}"] = float(u[j + 1])
            out[f"load:{end}"] = s_c
            out[f"end:{end}"] = self.seg[end].length - s_c
        return out

    def contact_point(self, u, end) -> dict:
        """The held contact: its arc position from the centre and its abscissa."""
        j = self._contact_index(end)
        sign = 1.0 if end == "right" else -1.0
        s = self._segments(u, 41)[end]
        k = int(np.argmin(np.abs(s[0] - float(u[j]))))
        return {"s": float(self.s_e + sign * u[j]), "x": float(s[2][k]), "y": 0.0}

    # -- the mechanics -----------------------------------------------------------------
    def _pieces_of(self, end, U):
        """(end piece, its start q, its length; loaded segment's length) in u or its
        jets: the end piece shot from the end under the end's reaction."""
        k, j = IDX[end], self._contact_index(end)
        seg = self.seg[end]
        s_c = U[j]
        length = seg.length - s_c
        return (Segment(self.phi, float(length), seg.support), [U[k], U[k + 1], U[k + 2]],
                length, s_c)

    def _loaded_piece(self, end, s_c, kappa_c, U):
        k, j = IDX[end], self._contact_index(end)
        return (Segment(self.phi, float(s_c), self.seg[end].support, free="kappa",
                        theta_end=self.touch_angles[end]),
                [kappa_c, U[k + 1], U[k + 2] + U[j + 1]])

    def _end_shot(self, end, u, rtol, method):
        """As the full arch's: the state at the load point relative to the end, its
        gradient, and the conditions theta = pi and z = 0 at the contact."""
        if end not in self.substrate_contacts:
            return super()._end_shot(end, u, rtol, method)
        U = jets.variables(u)
        seg, q, length, s_c = self._pieces_of(end, U)
        a = jets.shoot(self, seg, q, rtol, method, length=length)
        seg_b, q_b = self._loaded_piece(end, s_c, a[1], U)
        b = jets.shoot(self, seg_b, q_b, rtol, method, length=s_c)
        y = [b[0], b[1], a[2] + b[2], a[3] + b[3]]
        return (np.array([float(j) for j in y]), np.vstack([j.g for j in y]),
                [(float(a[0]) - self.touch_angles[end], a[0].g), (float(a[3]), a[3].g)], 0.0)

    def _evaluate(self, u, rtol, method=None):
        obs, g = super()._evaluate(u, rtol, method)
        e = np.eye(len(u))
        for end in self._contacts():
            j = self._contact_index(end)
            sign = 1.0 if end == "right" else -1.0
            obs[f"N_substrate_{end}"], g[f"N_substrate_{end}"] = float(u[j + 1]), e[j + 1]
            obs[f"s_substrate_{end}"] = float(self.s_e + sign * u[j])
            obs["P"] = obs["P"] + float(u[j + 1])
            g["P"] = g["P"] + e[j + 1]
        return obs, g

    def _equations(self, obs, g):
        return super()._equations(obs, g) + [
            (obs[f"cut_{i}"], g[f"cut_{i}"]) for i in range(2 * len(self.substrate_contacts))]

    # -- shapes, gaps, energy ----------------------------------------------------------
    def _piece_shapes(self, end, u, rtol, n):
        """The loaded segment's and the end piece's shapes (s, theta, kappa, x, z),
        each from its load-side start, x and z from its own end (the contact, the
        end)."""
        seg, q, length, s_c = self._pieces_of(end, [float(v) for v in u])
        m_a = max(5, 2 * int(n * seg.length / 2) + 1)
        a = seg.shape([float(v) for v in q], rtol, m_a, self.shots)
        seg_b, q_b = self._loaded_piece(end, s_c, float(a[2][0]), [float(v) for v in u])
        m_b = max(5, 2 * int(n * seg_b.length / 2) + 1)
        b = seg_b.shape([float(v) for v in q_b], rtol, m_b, self.shots)
        return b, a

    def _loaded_shape(self, end, u, rtol, n):
        if end not in self.substrate_contacts:
            return super()._loaded_shape(end, u, rtol, n)
        (sb, thb, kab, xb, zb), (sa, tha, kaa, xa, za) = self._piece_shapes(end, u, rtol, n)
        s_c = sb[-1]
        return (np.concatenate([sb, s_c + sa[1:]]), np.concatenate([thb, tha[1:]]),
                np.concatenate([kab, kaa[1:]]), np.concatenate([xb + xa[0], xa[1:]]),
                np.concatenate([zb + za[0], za[1:]]))

    def _arm_substrate_gap(self, end, u, s, th, z):
        """Clearance of a held arm: z / ((s - s_c)^2 (length - s)), finite at both its
        zeros of z: -kappa_c cos(theta_c) / (2 (length - s_c)) at the contact (the rod
        tangent to the substrate and rising on both sides), sin(theta_end) /
        (length - s_c)^2 at the end. It turns negative where the contact's curvature does (the rod would lie
        along the substrate there) or the rod dips below it elsewhere."""
        if end not in self.substrate_contacts:
            return super()._arm_substrate_gap(end, u, s, th, z)
        j = self._contact_index(end)
        s_c, length = float(u[j]), self.seg[end].length
        seg, q, _, _ = self._pieces_of(end, [float(v) for v in u])
        kappa_c = self._shoot(seg, q, self.rtol).y0[1]       # the end piece's, at the contact
        obs = self.observe(u)
        with np.errstate(divide="ignore", invalid="ignore"):
            at_c, at_end = np.abs(s - s_c) <= 1e-12, s >= length - 1e-12
            den = np.where(at_c | at_end, 1.0, (s - s_c) ** 2 * (length - s))
            rise = -0.5 * kappa_c * np.cos(self.touch_angles[end])
            gap = np.where(at_c, rise / (length - s_c),
                           np.where(at_end, np.sin(obs[f"theta_end_{end}"]) / (length - s_c) ** 2,
                                    z / den))
        return gap, np.ones(len(s), dtype=bool)

    def _arm_energy(self, end, u, n, rtol) -> float:
        """A held arm's: each piece on its own (uniform) samples, for Simpson's rule."""
        if end not in self.substrate_contacts:
            return super()._arm_energy(end, u, n, rtol)
        return sum(0.5 * _simpson((ka - self.phi) ** 2, s)
                   for s, _, ka, _, _ in self._piece_shapes(end, u, rtol, n))

    def as_collocation(self, u):   # pragma: no cover - guarded by the protocol
        raise ValueError("collocation does not follow a rod held on the substrate")
