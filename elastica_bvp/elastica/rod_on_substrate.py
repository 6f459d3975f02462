"""A full arch whose rod touches the substrate between an end and the load point.

A clamped arch pushed hard bends the rod beside its clamp down to the
substrate, outside the clamp; a hinged arch that sways sideways lays one arm
down on it; an arch pushed near one end lays the other arm's rod down. The
first touch of a smooth rod with the flat substrate, away from its ends and
the load point, is tangential: there theta = pi in the end's frame and z = 0.
This model holds the rod there with a point force (T, N), N >= 0, and lets
the contact point roll along the rod. Two pieces of rod carry force on the
touching arm:

* the *end piece*, from the end (under the end's own support: a clamp's angle
  fixed and its curvature the unknown, a moment-free end's angle the unknown)
  under the end's reaction (f_x, f_y), to the contact at arc length s_c from
  the load point, where theta = theta_c and z = 0 (two equations);
* the *loaded segment*, from the contact (theta = theta_c, the end piece's
  curvature there, continuous: a point force carries no moment) under
  (f_x + T, f_y + N), to the load point.

theta_c is the multiple of pi the rod's angle has at the touch (``touch_angles``):
pi where the rod runs outward along the substrate (beside a clamp), 0 or 2 pi
where it runs inward (a swayed arm laid down toward the centre). The rod rises
on both sides as z'' = -kappa cos(theta_c).

The contact's law on the substrate (``contact_modes``), one equation: beside a
clamp, a hinge, a frictionless or a spring end the substrate is taken
frictionless (T = 0: a clamp or a hinge has no friction coefficient of its own,
and a frictionless or spring end's substrate has none). Under a friction end's
arm it is that end's substrate, with its mu, and the contact obeys
Amontons-Coulomb as an end does (supports.Support.condition): stuck, the rod
rolls on the substrate without slipping, so the material point in contact
stands still and the *slide coordinate* x_c - cos(theta_c) s_c (the end's
frame) keeps its anchor; slipping, T = -+ mu N the way the slide goes.

Unknowns: the full arch's (full_arch.py, one piece per end), with (s_c, N, T) of
each touching end before the control (the right end's first). f_y stays the
end's own reaction, so the end's support condition and its friction cone (for
the other end) read what they read on the free arch; the load P is the sum of
the ends' reactions and the contacts' pushes, and the indenter's Q takes the
contacts' T with the ends' f_x. The end's dx is its own (the end piece is shot
from it). The Jacobian is the chain rule through the two shots (jets.py).

Observables per touching end: ``N_substrate_<end>`` and ``T_substrate_<end>``,
the push (T outward positive, in the end's frame, as f_x), ``s_substrate_<end>``,
the contact's arc position from the centre (positive toward the right end, as
the events' ``where``), and ``slide_substrate_<end>``. ``contact_margins`` are
what must stay positive: the push (its zero releases the rod,
``substrate_release``), the contact's room on the rod toward the load point and
toward the end, and a stuck contact's friction margins mu N +- T.
"""
from __future__ import annotations

import numpy as np

from . import jets
from .arch import Segment, recast
from .full_arch import FullArch
from .half_arch import _simpson
from .tip_on_tail import IDX
# The supports whose arm this model can hold on the substrate (a friction end's
# with the end's mu at the contact, the others' frictionless)
TOUCHING = ("clamped", "pinned", "frictionless", "spring", "friction")
# Newton on the touch (N = 0 held): at most this many iterations, to a scaled
# residual of tol (the first continuation step corrects to tol/10 from there)
TOUCH_ITERATIONS = 30


# the unknowns of each held contact: s_c, N and the horizontal push T
WIDTH = 3


class FullArchRodOnSubstrate(FullArch):
    substrate_contacts = frozenset()
    touch_angles = {}       # end -> theta_c, the rod's angle at its contact (a multiple of pi)
    # end -> the contact's mode on the substrate: "free" (frictionless), or on a friction
    # end's substrate "stuck", "slip_out", "slip_in" (supports.Support.condition), and a
    # stuck contact's slide coordinate (``slide_substrate_<end>``) where it sticks
    contact_modes = {}
    contact_anchor = {}

    # -- the unknowns ------------------------------------------------------------------
    def _contacts(self):
        """The touching ends in the order of their (s_c, N, T) unknowns."""
        return [e for e in ("right", "left") if e in self.substrate_contacts]

    def _contact_index(self, end) -> int:
        return 7 + WIDTH * self._contacts().index(end)

    def contact_mode(self, end) -> str:
        return self.contact_modes.get(end, "free")

    def _rescale(self):
        super()._rescale()
        fw = max(self.f, self.force_scale)
        self._extra_scales(self.substrate_contacts, [self.ang, fw, fw], [])
        # the law's equation: a stuck contact's is a length, the others' a force
        self.residual_scale = np.concatenate([self.residual_scale] + [
            [self.ang, self.a, self.a if self.contact_mode(e) == "stuck" else self.fh]
            for e in self._contacts()])

    def with_contact_modes(self, modes, anchors=None):
        """The same geometry with these held contacts' modes (and stuck anchors)."""
        return recast(self, type(self), contact_modes={**self.contact_modes, **modes},
                      contact_anchor={**self.contact_anchor, **(anchors or {})})

    def for_large_forces(self, u):
        return None      # each of its pieces of rod is shot whole

    def _cut_slices(self):
        """The paired unknowns beyond the ends' own: both contacts' (s_c, N)."""
        return self._paired_slices(self.substrate_contacts, WIDTH)

    def is_mirror_symmetric(self, u, eps: float) -> bool:
        return (len(self.substrate_contacts) != 1
                and self.contact_mode("left") == self.contact_mode("right")
                and super().is_mirror_symmetric(u, eps))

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
        lifted). Else None."""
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
        load point}, at their touch (N = T = 0): the model and its unknowns,
        corrected onto the touch itself (the sampled contact is located between
        samples), or None where Newton does not reach it. A friction end's contact
        starts stuck where it touched (the contact rules may make it slip)."""
        if full.pieces > 1:            # this model shoots each piece of rod whole
            full, u = full.with_pieces(u, 1)
        ends = set(full.substrate_contacts) | set(touches)
        angles = dict(getattr(full, "touch_angles", {}))
        for end, sigma in touches.items():
            s, th = full._segments(u, 241)[end][:2]
            angles[end] = np.pi * round(float(np.interp(sigma, s, th)) / np.pi)
        modes = {e: m for e, m in getattr(full, "contact_modes", {}).items() if e not in touches}
        new = recast(full, cls, substrate_contacts=frozenset(ends), touch_angles=angles,
                     contact_modes=modes,
                     contact_anchor=dict(getattr(full, "contact_anchor", {})))
        old = {e: u[full._contact_index(e):full._contact_index(e) + WIDTH]
               for e in full.substrate_contacts}
        extra = [v for e in new._contacts()
                 for v in (old[e] if e in old else (touches[e], 0.0, 0.0))]
        v = np.concatenate([np.asarray(u[:7], dtype=float), extra, [float(u[-1])]])
        v = new._touch(v, list(touches))
        if v is None:
            return None
        rough = [e for e in touches if new.supports[e].has_friction]
        if rough:
            obs = new.observe(v)
            new = new.with_contact_modes({e: "stuck" for e in rough},
                                         {e: obs[f"slide_substrate_{e}"] for e in rough})
        return new, v

    def _touch(self, v, ends):
        """Newton onto the touch of ``ends`` (their pushes held at 0), from v: the
        touch's own point, or None. The contacts' two equations each fix s_c and,
        with the control free, where the touch is; a symmetric pair touches at
        once, so the system is consistent but not square (least squares). Their
        horizontal pushes T are held at 0 too, their law's equation (frictionless)
        then holding of itself."""
        fixed = [self._contact_index(e) + i for e in ends for i in (1, 2)]
        free = [i for i in range(len(v)) if i not in fixed]
        w = np.array(v, dtype=float)
        w[fixed] = 0.0
        worst = np.inf
        for _ in range(TOUCH_ITERATIONS):
            if not all(0.0 < m for k, m in self.contact_margins(w).items()
                       if k.startswith(("load", "end"))):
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
        keep = [self._contact_index(e) + i for e in self._contacts() if e != end
                for i in range(WIDTH)]
        v = np.concatenate([np.asarray(u[:7], dtype=float), np.asarray(u, dtype=float)[keep],
                            [float(u[-1])]])
        if rest:
            return recast(self, type(self), substrate_contacts=rest,
                          touch_angles={e: self.touch_angles[e] for e in rest},
                          contact_modes={e: m for e, m in self.contact_modes.items() if e != end},
                          contact_anchor={e: a for e, a in self.contact_anchor.items()
                                          if e != end}), v
        new = recast(self, FullArch)
        for name in ("substrate_contacts", "touch_angles", "contact_modes", "contact_anchor"):
            new.__dict__.pop(name, None)
        return new, v

    def contact_margins(self, u) -> dict:
        """What must stay > 0 while each rod is held: ``release:<end>`` its push,
        ``load:<end>`` the contact's room toward the load point, ``end:<end>`` toward
        the end; and a stuck contact's friction margins on a friction end's
        substrate, ``slip_out:<end>`` and ``slip_in:<end>`` (mu N +- T)."""
        out = {}
        for end in self._contacts():
            j = self._contact_index(end)
            s_c = float(u[j])
            out[f"release:{end}"] = float(u[j + 1])
            out[f"load:{end}"] = s_c
            out[f"end:{end}"] = self.seg[end].length - s_c
            if self.contact_mode(end) == "stuck":
                margin = self.supports[end].friction_margin({"fx": float(u[j + 2]),
                                                             "fy": float(u[j + 1])})
                out.update({f"{k}:{end}": m for k, m in margin.items()})
        return out

    def margin_names(self, end):
        """The names of ``contact_margins``' entries for this end (before the ':')."""
        names = ["release", "load", "end"]
        return names + (["slip_out", "slip_in"] if self.contact_mode(end) == "stuck" else [])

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
                [kappa_c, U[k + 1] + U[j + 2], U[k + 2] + U[j + 1]])

    def _end_shot(self, end, u, rtol, method):
        """As the full arch's: the state at the load point relative to the end, its
        gradient, and at the contact the conditions theta = theta_c and z = 0, and
        then its slide coordinate (``slide_substrate_<end>``, not a condition).

        The slide coordinate is x_c - cos(theta_c) s_c in the end's frame: where the
        rod, unrolled from the contact, would put its load point. A rod that rolls
        on the substrate without slipping keeps it (the material point touching it
        stands still, and the contact moves by ds_c along the flat rod), so it is a
        stuck contact's anchor, as dx is a stuck end's."""
        if end not in self.substrate_contacts:
            return super()._end_shot(end, u, rtol, method)
        U = jets.variables(u)
        seg, q, length, s_c = self._pieces_of(end, U)
        a = jets.shoot(self, seg, q, rtol, method, length=length)
        seg_b, q_b = self._loaded_piece(end, s_c, a[1], U)
        b = jets.shoot(self, seg_b, q_b, rtol, method, length=s_c)
        y = [b[0], b[1], a[2] + b[2], a[3] + b[3]]
        sign = 1.0 if end == "right" else -1.0
        cos_c, j = np.cos(self.touch_angles[end]), self._contact_index(end)
        slide = sign * float(u[6]) - float(b[2]) - cos_c * float(u[j])
        g_slide = -b[2].g
        g_slide[6] += sign
        g_slide[j] -= cos_c
        return (np.array([float(j) for j in y]), np.vstack([j.g for j in y]),
                [(float(a[0]) - self.touch_angles[end], a[0].g), (float(a[3]), a[3].g),
                 (slide, g_slide)], 0.0)

    def _evaluate(self, u, rtol, method=None):
        obs, g = super()._evaluate(u, rtol, method)
        e = np.eye(len(u))
        for i, end in enumerate(self._contacts()):
            j = self._contact_index(end)
            sign = 1.0 if end == "right" else -1.0
            obs[f"N_substrate_{end}"], g[f"N_substrate_{end}"] = float(u[j + 1]), e[j + 1]
            obs[f"T_substrate_{end}"], g[f"T_substrate_{end}"] = float(u[j + 2]), e[j + 2]
            obs[f"s_substrate_{end}"] = float(self.s_e + sign * u[j])
            # the contact's conditions, then its slide coordinate (_end_shot)
            for name, c in ((f"theta_substrate_{end}", 3 * i), (f"z_substrate_{end}", 3 * i + 1),
                            (f"slide_substrate_{end}", 3 * i + 2)):
                obs[name], g[name] = obs.pop(f"cut_{c}"), g.pop(f"cut_{c}")
            obs["P"] = obs["P"] + float(u[j + 1])
            g["P"] = g["P"] + e[j + 1]
            # the contact's horizontal push reaches the load point with the end's
            # (end frames: outward positive; Q = fx_left - fx_right on the free arch)
            obs["Q"] = obs["Q"] - sign * float(u[j + 2])
            g["Q"] = g["Q"] - sign * e[j + 2]
        return obs, g

    def _equations(self, obs, g):
        """The full arch's, then per held contact theta = theta_c, z = 0 and its
        law on the substrate: frictionless (T = 0), stuck where it touched
        (``contact_anchor``), or slipping (T = -+ mu N), as an end's
        (supports.Support.condition)."""
        out = super()._equations(obs, g)
        for end in self._contacts():
            out += [(obs[f"theta_substrate_{end}"], g[f"theta_substrate_{end}"]),
                    (obs[f"z_substrate_{end}"], g[f"z_substrate_{end}"])]
            names = {"dx": f"slide_substrate_{end}", "fx": f"T_substrate_{end}",
                     "fy": f"N_substrate_{end}"}
            out.append(self.supports[end].condition(
                self.contact_mode(end), {k: obs[n] for k, n in names.items()},
                {k: g[n] for k, n in names.items()}, self.contact_anchor.get(end, 0.0)))
        return out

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

    def as_collocation(self, u):   # the protocol says so where a stall asks for it
        raise ValueError("collocation does not follow a rod held on the substrate")
