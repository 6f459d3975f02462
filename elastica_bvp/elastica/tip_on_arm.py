"""A full arch whose rolled tip rests on the other arm's loaded rod.

On a deep arch folding asymmetrically one end may roll while the other still
stands on its tip. The rolled end's tail curls up off the substrate, and its
tip can come down on the other arm, beside that end, at a point of its loaded
rod (self_gap.py finds the touch). Where the *toucher*'s tip lands there, this
model holds it: the two push on each other with a frictionless force N >= 0
along the arm's normal, and the contact point may slide along the arm. It is
the sibling of tip_on_tail.py (a tip on the other end's rolled tail), with the
same margins, and the protocol decides and follows it the same way
(contact_rules.py). A rolled spring end touches with its lifted tip
(spring_tip_on_arm.py, through ``_tail_force`` and ``DX_AT_TIP``).
Four pieces of rod carry force:

* the toucher's tail, from its tip (moment-free: kappa = phi, angle
  ``theta_tip``) under the push N n, to its rolling contact, where theta = pi;
* the toucher's loaded segment, from that contact under N n plus the
  substrate's force, to the load point;
* the other's outer piece, from its end (standing on the substrate: moment-
  free, its angle the end's unknown; or clamped or a pressed hinge, its
  curvature the unknown) under the substrate's force, to the contact point, a
  distance ``sigma`` from the load point along the arm;
* the other's inner piece, from the contact point (theta and kappa
  continuous) under the substrate's force and -N n, to the load point.

Unknowns ``u = (q_R, q_L, x_p, theta_tip, N, sigma, lam)``: those of the full
arch (full_arch.py: the toucher's ``(s_c, f_x, f_y)``, the other's
``(theta_end, f_x, f_y)``), with three of the contact before the control.
The three equations added: theta = pi at the toucher's rolling contact and
the tip on the contact point (x and y). The Jacobian is the chain rule
through the shots (jets.py), as for the tip on a tail; the inner piece starts
at the outer one's angle, whose jet enters by the elastica's rotation
invariance (``jets.shoot``'s ``theta_end``).
"""
from __future__ import annotations

import numpy as np

from . import jets, ode
from .arch import Segment, recast
from .full_arch import FullArch
from .supports import other_end
from .tip_on_tail import (IDX, FullArchTipOnTail, _tangent, _to_frame, arcs_from_load, at_tip,
                          side_before)


class FullArchTipOnArm(FullArchTipOnTail):
    """A tip held on the other arm's loaded rod; a FullArchTipOnTail in what the
    protocol asks of a hold (``contact_margins``, ``released``, ``held_where``,
    ``N_contact``), with its own pieces of rod."""

    toucher = "left"
    other_rolled = False    # the other end rolled too, the contact on its loaded rod
    TOUCH = "tip on arm"       # the events' "ends"
    # the toucher's dx is its rolling contact's (plus its anchor's rolled-off
    # length), or its tip's where a spring pulls the tip
    DX_AT_TIP = False
    RELEASED = FullArch     # the model once the tip leaves the arm
    MARGINS = ("push", "arm_end", "arm_load", "angle")

    @property
    def contact_name(self) -> str:
        return f"the {self.other} arm"

    @property
    def rolling_ends(self):
        return frozenset({self.toucher, self.other} if self.other_rolled else {self.toucher})

    def _rescale(self):
        f, fh, a, ang = self.f, self.fh, self.a, self.ang
        t, o = IDX[self.toucher], IDX[self.other]
        scale = [0.0] * 11
        scale[t], scale[t + 1], scale[t + 2] = ang, fh, f
        scale[o], scale[o + 1], scale[o + 2] = ang, fh, f
        scale[6:] = [a, ang, fh, a, self.lam_scale]
        self.scale = np.array(scale)
        self.residual_scale = np.array([
            ang, 1.0, a, self.lam_scale, self.horizontal_scale("right"),
            self.horizontal_scale("left"), self.indenter_scale,
            ang, a, a])

    # -- the transitions -----------------------------------------------------------
    @classmethod
    def start(cls, full, u, where, u_before):
        """At a located self contact of a full arch with a rolled end: this model and
        its unknowns (N = 0), or None where the contact is not a rolled end's tip on
        the other arm's loaded rod (that end standing on its tip, or rolled with the
        point between its rolling contact and the load point)."""
        rolled = set(full.rolling_ends)
        if not rolled or isinstance(full, (FullArchTipOnTail, cls)):
            return None
        if full.pieces > 1:         # this model shoots each piece of rod whole
            _, u_before = full.with_pieces(u_before, 1)
            full, u = full.with_pieces(u, 1)
        s_from = arcs_from_load(full, where)
        springs = frozenset(getattr(full, "spring_tails", ()))
        for toucher in sorted(rolled):
            other = other_end(toucher)
            if other in full.lying_ends or full.modes[other] == "lifted":
                continue            # a lying or lifted other end: not this geometry
            if springs != cls._spring_tails(toucher):
                continue            # the tails this model loads, or a spring's on the arm
            sigma = s_from[other]
            reach = float(u[IDX[other]]) if other in rolled else full.seg[other].length
            if at_tip(full, s_from[toucher], toucher) and 0.0 < sigma < reach:
                break
        else:
            return None
        new = recast(full, cls, toucher=toucher, other_rolled=other in rolled)
        v = np.concatenate([u[:7], [cls._tip_angle(full, u, toucher), 0.0, sigma], u[-1:]])
        new.side = side_before(full, u_before, toucher, other)
        return new, v

    @staticmethod
    def _spring_tails(toucher) -> frozenset:
        """The spring tails this model holds with ``toucher`` touching: none (its
        toucher's tail is force-free but for the push)."""
        return frozenset()

    @staticmethod
    def _tip_angle(full, u, toucher) -> float:
        """The toucher's tip angle at the touch: its force-free tail's."""
        return np.pi + full.phi * (full.seg[toucher].length - float(u[IDX[toucher]]))

    def can_roll(self, end) -> bool:
        """The other end, standing on a moment-free tip, may roll while the tip is
        held on its arm (the contact then between its rolling contact and the load
        point); a spring's roll would load its tail, which this model does not."""
        return (end == self.other and not self.other_rolled
                and self.supports[end].kind != "spring" and super().can_roll(end))

    def switch_rolling(self, u, end):
        """The other end rolls at its tip (s_c = its length) or unrolls (theta_end = pi),
        the tip held on its arm throughout."""
        if end != self.other:
            raise ValueError(f"the held toucher ({end}) does not switch its rolling here")
        v = np.array(u, dtype=float)
        v[IDX[end]] = np.pi if self.other_rolled else self.seg[end].length
        return recast(self, type(self), other_rolled=not self.other_rolled), v

    def released(self, u):
        """At N = 0: the full arch with the toucher rolled, in the same state (a
        spring toucher's tail keeps its tip angle, the unknown after the ends')."""
        free = recast(self, self.RELEASED, rolling_ends=self.rolling_ends)
        for key in ("toucher", "side", "other_rolled"):
            free.__dict__.pop(key, None)
        return free, np.concatenate([u[:7 + len(self.spring_tails)], u[10:11]])

    # -- the mechanics -------------------------------------------------------------
    def _outer_piece(self, U):
        """The other's outer piece (from its end to the contact point), its start and
        its length, in u or its jets (jets.py): from a standing end (its angle the
        unknown, or its curvature at a clamp or a pressed hinge) or a rolling
        contact (theta = pi, kappa = phi: the free tail's)."""
        k = IDX[self.other]
        length = self._arm_end(U) - U[9]
        if self.other_rolled:
            seg, q0 = Segment(self.phi, float(length), self.supports[self.other]), np.pi
        else:       # its end's own unknown: theta (moment-free) or kappa (clamped, pressed)
            end = self.seg[self.other]
            seg = Segment(self.phi, float(length), end.support, free=end.free,
                          theta_end=end.theta_end)
            q0 = U[k]
        return seg, [q0, U[k + 1], U[k + 2]], length

    def _arm_end(self, u):
        """The other's loaded length: to its end, or to its rolling contact."""
        return u[IDX[self.other]] if self.other_rolled else self.seg[self.other].length

    def _push_at(self, N, theta_c):
        """The contact's force on the toucher's tip (substrate coordinates), normal to
        the other arm, whose angle at the contact is theta_c (its own frame)."""
        n = self._normal(theta_c)
        return np.array([N * n[0], N * n[1]])

    def _shots(self, U, rtol, method):
        """The jets of the four pieces' start states, and the push's."""
        t, o = self.toucher, self.other
        kt, ko = IDX[t], IDX[o]
        seg, q, length = self._outer_piece(U)
        outer = jets.shoot(self, seg, q, rtol, method, length=length)
        F = self._push_at(U[8], outer[0])
        Ft, Fo = _to_frame(t, F), _to_frame(o, -F)
        sup_t, sup_o = self.supports[t], self.supports[o]
        ln_tail = self.seg[t].length - U[kt]
        Fs = self._tail_force(Ft, U)
        tail = jets.shoot(self, Segment(self.phi, float(ln_tail), sup_t),
                          [U[7], Fs[0], Fs[1]], rtol, method, length=ln_tail)
        load_t = jets.shoot(self, Segment(self.phi, float(U[kt]), sup_t, free="kappa",
                                          theta_end=np.pi),
                            [tail[1], Ft[0] + U[kt + 1], Ft[1] + U[kt + 2]], rtol, method,
                            length=U[kt])
        inner = jets.shoot(self, Segment(self.phi, float(U[9]), sup_o, free="kappa",
                                         theta_end=float(outer[0])),
                           [outer[1], Fo[0] + U[ko + 1], Fo[1] + U[ko + 2]], rtol, method,
                           length=U[9], theta_end=outer[0])
        return {"tail": tail, "load": load_t, "outer": outer, "inner": inner, "F": F}

    def _tail_force(self, Ft, u):
        """The force on the toucher's tail (its frame): the push alone, the tail
        beyond the rolling contact being force-free otherwise."""
        return Ft

    @staticmethod
    def _to_substrate(end, x_end, d):
        """Substrate abscissa of a point a frame offset d (along the arm's frame x) from
        a point at substrate abscissa x_end."""
        return x_end + d if end == "right" else x_end - d

    def _jets(self, u, rtol, method):
        t, o = self.toucher, self.other
        U = jets.variables(u)
        sh = self._shots(U, rtol, method)
        x_p = U[6]
        Lt, I, O, T = sh["load"], sh["inner"], sh["outer"], sh["tail"]
        # the toucher's rolling contact, its tip; the other's end and contact point
        x_c = self._to_substrate(t, x_p, -Lt[2])
        tip = (self._to_substrate(t, x_c, -T[2]), -T[3])
        x_t = tip[0] if self.DX_AT_TIP else x_c
        z_p = I[3] + O[3]
        x_end = self._to_substrate(o, x_p, -(I[2] + O[2]))
        cp = (self._to_substrate(o, x_end, O[2]), O[3])
        ang = {t: Lt, o: I}
        obs = {"theta_R0": ang["right"][0], "theta_L0": ang["left"][0],
               "kappa_R0": ang["right"][1], "kappa_L0": ang["left"][1],
               "z_R": Lt[3] if t == "right" else z_p, "z_L": Lt[3] if t == "left" else z_p,
               "fx_right": U[1], "fy_right": U[2], "fx_left": U[4], "fy_left": U[5],
               f"dx_{t}": ((x_t if t == "right" else -x_t) - self.x0
                           + self._rolled_off_jet(t, U)),
               f"dx_{o}": ((x_end if o == "right" else -x_end) - self.x0
                           + self._rolled_off_jet(o, U)),
               "dy": self.z_p0 - z_p, "P": U[2] + U[5], "lam": U[10], "x_p": x_p,
               "Q": U[4] - U[1], "N_contact": U[8], "theta_c_toucher": T[0],
               "gap_x": tip[0] - cp[0], "gap_y": tip[1] - cp[1], "x_t": cp[0], "y_t": cp[1],
               "theta_arm": O[0], "lift_right": 0.0, "lift_left": 0.0,
               # a spring tail's tip is lifted, at its own angle
               f"theta_end_{t}": U[7] if t in self.spring_tails else np.pi,
               f"kappa_end_{t}": self.phi,
               f"s_contact_{t}": U[IDX[t]],
               f"theta_end_{o}": np.pi if self.other_rolled else (
                   U[IDX[o]] if self.seg[o].free == "theta" else self.seg[o].theta_end),
               f"kappa_end_{o}": U[IDX[o]] if self.seg[o].free == "kappa" and not
               self.other_rolled else self.phi}
        if self.other_rolled:
            obs[f"s_contact_{o}"] = U[IDX[o]]
        return obs

    def _equations(self, obs, g):
        rows = FullArch._equations(self, obs, g)
        return rows + [(obs["theta_c_toucher"] - np.pi, g["theta_c_toucher"]),
                       (obs["gap_x"], g["gap_x"]), (obs["gap_y"], g["gap_y"])]

    def _contact_point(self, u):
        """The contact point on the other arm and the arm's tangent there."""
        obs = self._values(u, self.rtol, None)
        return np.array([obs["x_t"], obs["y_t"]]), _tangent(self.other, obs["theta_arm"])

    # -- the contact's margins, the gaps -------------------------------------------------
    def contact_margins(self, u) -> dict:
        """As for a tip on a tail: ``push``, N; ``arm_end`` and ``arm_load``, the
        contact point's arc distance from the other's end and from the load point;
        ``angle``, the sine of the angle between the toucher's rod behind its tip and
        the arm, on the side the tip rests on. (The arm's angle at the contact is
        its outer piece's: one shot, not the four of ``_values``.)"""
        seg, q, _ = self._outer_piece(u)
        theta_arm = float(self._shoot(seg, q, self.rtol, None).y0[0])
        t_tip = _tangent(self.toucher, float(u[7]))
        return {"push": float(u[8]), "arm_end": float(self._arm_end(u) - u[9]),
                "arm_load": float(u[9]), "angle": float(-(t_tip @ self._normal(theta_arm)))}

    def _contact_arc(self, u) -> float:
        return float(u[9])

    # -- shapes, energy (the gaps are the tip on a tail's) -----------------------------
    def _pieces(self, u, n, rtol=None):
        """Per end: (s, theta, kappa, x, z) from the load point to the tip, in
        substrate coordinates."""
        rtol = rtol or max(self.rtol, 1e-10)
        t, o = self.toucher, self.other
        kt, ko = IDX[t], IDX[o]
        obs = self._values(u, self.rtol, None)
        outer_seg, q_out, _ = self._outer_piece(u)
        no = max(5, 2 * int(n * outer_seg.length / 2) + 3)
        so, tho, kao, xo, zo = outer_seg.shape(q_out, rtol, no, self.shots)
        F = self._push_at(float(u[8]), float(tho[0]))
        Ft, Fo = _to_frame(t, F), _to_frame(o, -F)
        sigma = float(u[9])
        ni = max(5, 2 * int(n * sigma / 2) + 1)
        si, thi, kai, xi, zi = Segment(self.phi, sigma, self.supports[o], free="kappa",
                                       theta_end=float(tho[0])).shape(
            [kao[0], Fo[0] + u[ko + 1], Fo[1] + u[ko + 2]], rtol, ni, self.shots)
        x_end = self.x0 + obs[f"dx_{o}"] - self._rolled_off(o, u)
        s_o = np.concatenate([si, sigma + so[1:]])
        th_o, ka_o = np.concatenate([thi, tho[1:]]), np.concatenate([kai, kao[1:]])
        x_o, z_o = np.concatenate([xi + xo[0], xo[1:]]), np.concatenate([zi + zo[0], zo[1:]])
        if self.other_rolled:       # the force-free tail beyond its rolling contact
            sig, thr, xr, zr = ode.rolled_tail(self.phi, self.seg[o].length - s_o[-1], n)
            s_o, th_o = np.concatenate([s_o, s_o[-1] + sig]), np.concatenate([th_o, thr])
            ka_o = np.concatenate([ka_o, np.full(len(sig), self.phi)])
            x_o, z_o = np.concatenate([x_o, xr]), np.concatenate([z_o, zr])
        other = (s_o, th_o, ka_o, x_end + x_o, z_o)
        ln_tail = self.seg[t].length - float(u[kt])
        nt = max(5, 2 * int(n * ln_tail / 2) + 3)
        Fs = self._tail_force(Ft, u)
        st, tht, kat, xt, zt = Segment(self.phi, ln_tail, self.supports[t]).shape(
            [u[7], Fs[0], Fs[1]], rtol, nt, self.shots)
        s_c = float(u[kt])
        nl = max(5, 2 * int(n * s_c / 2) + 1)
        sl, thl, kal, xl, zl = Segment(self.phi, s_c, self.supports[t], free="kappa",
                                       theta_end=np.pi).shape(
            [kat[0], Ft[0] + u[kt + 1], Ft[1] + u[kt + 2]], rtol, nl, self.shots)
        # the contact's abscissa (the end's frame), from the one dx is measured at
        x_c = self.x0 + obs[f"dx_{t}"] - self._rolled_off(t, u)
        if self.DX_AT_TIP:
            x_c -= xt[-1] - xt[0]
        touch = (np.concatenate([sl, s_c + st[1:]]), np.concatenate([thl, tht[1:]]),
                 np.concatenate([kal, kat[1:]]),
                 np.concatenate([x_c + xl, x_c + xt[1:] - xt[0]]),
                 np.concatenate([zl, zt[1:] - zt[0]]))
        out = {}
        for end, (s, th, ka, x, z) in ((t, touch), (o, other)):
            out[end] = (s, th, ka, (1.0 if end == "right" else -1.0) * x, z)
        return out

    def energy(self, u, n: int = 401) -> float:
        from .half_arch import _simpson
        e = 0.0
        for end, (s, _, ka, _, _) in self._pieces(u, n, max(self.rtol, 1e-12)).items():
            # Simpson on each piece (equally spaced samples, an odd number each)
            # (the other's rolled tail beyond its contact is stress-free)
            cut = float(u[IDX[end]]) if end == self.toucher else float(u[9])
            hi = self.seg[end].length if end == self.toucher else float(self._arm_end(u))
            for lo, hi in ((0.0, cut), (cut, hi)):
                sel = (s >= lo - 1e-12) & (s <= hi + 1e-12)
                e += 0.5 * _simpson((ka[sel] - self.phi) ** 2, s[sel])
        return float(e)
