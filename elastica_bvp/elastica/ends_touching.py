"""A rolling half arch whose end touches its mirror image: the folded deep arch.

When a deep arch folds inward its ends roll onto the substrate (half_arch.py,
``rolling``) and their curled-up tails approach each other. Once the tips meet
at the symmetry axis they push on each other with a horizontal force N >= 0
(horizontal by symmetry, so frictionless), and the tail is no longer
force-free. Two segments, shot from the tip:

* the tail, s in [s_c, 1]: from the tip (theta_tip, kappa = phi: moment-free)
  with force (N, 0), to the contact, where theta(s_c) = pi (tangent to the
  substrate);
* the loaded segment, s in [0, s_c]: from the contact with the tail's
  curvature, under the force (N + f_x, f_y), the substrate's point force at
  the contact added, to the load point, where theta(0) = 0.

Unknowns ``u = (s_c, f_x, f_y, theta_tip, N, lam)``, with (f_x, f_y) the
substrate's force at the contact (at indices 1 and 2, as on the half arch, so
that the friction logic is the same); equations: theta(s_c) = pi, theta(0) = 0,
the tip on the axis x_tip = 0, the support condition on the contact's anchor
x_c + s_c - 1 (rolling without slip keeps it fixed), and the control. The tips
separate where N returns to 0: the tail is then the free arc of the rolling
model again.
"""
from __future__ import annotations

import numpy as np

from . import ode
from .arch import (Segment, along_substrate, recast as _recast, rolled_substrate_gap, smallest,
                   with_dips)
from .half_arch import HalfArch, _simpson


class HalfArchEndsTouching(HalfArch):
    rolling = True
    # the tips pressing on each other hold the arch against sidesway; the
    # antisymmetric check of the free half arch does not apply (see protocol)
    checks_sidesway = False

    def _rescale(self):
        self.scale = np.array([self.ang, self.fh, self.f, self.ang, self.fh, self.lam_scale])
        self.residual_scale = np.array([self.ang, self.ang, self.a,
                                        self.horizontal_scale("right"), self.lam_scale])

    @classmethod
    def from_rolling(cls, half, u):
        """At the tips' first touch (N = 0): the same state in these unknowns."""
        new = _recast(half, cls)
        sc = float(u[0])
        theta_tip = np.pi + half.phi * (1.0 - sc)     # the free tail's tip angle
        return new, np.array([sc, u[1], u[2], theta_tip, 0.0, u[3]])

    def to_rolling(self, u):
        """At separation (N = 0): back to the rolling half arch."""
        return _recast(self, HalfArch), np.array([u[0], u[1], u[2], u[5]])

    def to_tip_at_axis(self, u):
        """Where the contact has rolled back to the tip (s_c = 1, theta_tip = pi): the
        tip half arch, stuck on the axis, carrying the substrate's and the mirror's
        horizontal forces together."""
        new = _recast(self, HalfArch, rolling=False, at_axis=True, modes={"right": "stuck"},
                      dx_stick={"right": float(self.observe(u)["dx_right"])})
        return new, np.array([np.pi, u[1] + u[4], u[2], u[5]])

    def undeformed(self):
        raise ValueError("the ends touch only in a folded state")

    def as_collocation(self, u):   # pragma: no cover - guarded by the protocol
        raise ValueError("collocation does not follow touching ends")

    def _segments(self, u):
        """The tail (from the tip, with the tips' push N) and the loaded segment (from
        the contact: theta = pi known, its curvature the tail's there)."""
        sc = float(u[0])
        return (Segment(self.phi, 1.0 - sc, self.support),
                along_substrate(self.phi, sc, self.support))

    def _shots(self, u, rtol, method):
        sc, fx, fy, th_tip, N = (float(v) for v in u[:5])
        tail_seg, load_seg = self._segments(u)
        tail = self._shoot(tail_seg, [th_tip, N, 0.0], rtol, method)
        load = self._shoot(load_seg, [tail.y0[1], N + fx, fy], rtol, method)
        return tail, load

    def _evaluate(self, u, rtol, method=None):
        sc, fx, fy, th_tip, N, lam = (float(v) for v in u)
        tail, load = self._shots(u, rtol, method)
        yc, dc = tail.y0, tail.dy0            # state at s_c relative to the tip
        y0, d0 = load.y0, load.dy0            # state at 0 relative to the contact
        # d(state at s_c) / du; the tail's length is 1 - s_c
        Dc = np.zeros((4, 6))
        Dc[:, 0] = ode.rhs(0.0, yc, N, 0.0)
        Dc[:, 3] = dc[:, 0]
        Dc[:, 4] = dc[:, 1]
        # d(state at 0) / du: through kappa(s_c), the segment force and its length s_c
        D0 = np.outer(d0[:, 0], Dc[1])
        D0[:, 0] -= ode.rhs(0.0, y0, N + fx, fy)
        D0[:, 1] += d0[:, 1]
        D0[:, 4] += d0[:, 1]
        D0[:, 2] += d0[:, 2]
        e = np.eye(6)
        x_c = -y0[2]
        obs = {"theta_c": yc[0], "theta0": y0[0], "kappa0": y0[1], "x_tip": -(y0[2] + yc[2]),
               "fx_right": fx, "fy_right": fy, "dx_right": x_c + sc - 1.0 - self.x0,
               "dy": self.h - y0[3], "P": 2.0 * fy, "lam": lam, "Q": 0.0, "x_p": 0.0,
               "theta_end_right": th_tip, "kappa_end_right": self.phi, "s_contact": sc,
               "N_tips": N, "_x_load": y0[2]}
        for k in ("fx", "fy", "dx", "theta_end", "kappa_end"):
            obs[f"{k}_left"] = obs[f"{k}_right"]
        g = {"theta_c": Dc[0], "theta0": D0[0], "kappa0": D0[1], "x_tip": -(D0[2] + Dc[2]),
             "fx_right": e[1], "fy_right": e[2], "dx_right": -D0[2] + e[0],
             "dy": -D0[3], "lam": e[5], "P": 2.0 * e[2], "N_tips": e[4]}
        return obs, g

    def _equations(self, obs, g):
        return [(obs["theta_c"] - np.pi, g["theta_c"]), (obs["theta0"], g["theta0"]),
                (obs["x_tip"], g["x_tip"]), self.end_condition("right", obs, g),
                self.control_equation(obs, g)]

    def antisymmetric_det(self, u):   # pragma: no cover - guarded by checks_sidesway
        raise NotImplementedError

    # -- shapes, gaps, energy ---------------------------------------------------------
    def _two_shapes(self, u, n, rtol=None):
        sc, fx, fy, th_tip, N = (float(v) for v in u[:5])
        rtol = rtol or max(self.rtol, 1e-10)
        tail_seg, load_seg = self._segments(u)
        nt = max(5, 2 * int(n * (1.0 - sc) / 2) + 3)
        st, tht, kat, xt, zt = tail_seg.shape([th_tip, N, 0.0], rtol, nt, self.shots)
        nl = max(5, 2 * int(n * sc / 2) + 1)
        sl, thl, kal, xl, zl = load_seg.shape([kat[0], N + fx, fy], rtol, nl, self.shots)
        x_c = -xl[0]           # the contact's abscissa (x(0) = 0)
        # the tail's x, z are measured from the tip; shift them to the contact
        return (sl, thl, kal, x_c + xl, zl), (sc + st, tht, kat, x_c + xt - xt[0], zt - zt[0])

    def _half_shape(self, u, n, rtol=None):
        (sl, thl, _, xl, zl), (st, tht, _, xt, zt) = self._two_shapes(u, n, rtol)
        return (np.concatenate([sl, st[1:]]), np.concatenate([thl, tht[1:]]),
                np.concatenate([xl, xt[1:]]), np.concatenate([zl, zt[1:]]))

    def _gaps(self, u, n):
        """As for the rolling half arch, with the tip itself (on the axis) left out of
        the self gap: there the tail's x(s)/(1 - s) tends to -cos(theta_tip) > 0."""
        sc = float(u[0])
        (sl, thl, _, xl, zl), (st, tht, _, xt, zt) = self._two_shapes(u, n, self.rtol)
        with np.errstate(divide="ignore", invalid="ignore"):
            gx_load = np.where(sl > 0, xl / np.where(sl > 0, sl, 1.0), 1.0)
            gx_tail = np.where(st < 1, xt / np.where(st < 1, 1.0 - st, 1.0),
                               -np.cos(float(u[3])))
        s, x, z = np.concatenate([sl, st]), np.concatenate([xl, xt]), np.concatenate([zl, zt])
        gap_self = smallest(np.concatenate([gx_load, gx_tail]), s, x, z)
        s, _, x, z = with_dips(s, np.concatenate([thl, tht]), x, z)
        # both segments are tangent to the substrate at the contact
        gz = rolled_substrate_gap(s, z, sc, self.phi)
        return {"self": gap_self, "substrate": smallest(gz, s, x, z)}

    def energy(self, u, n: int = 401) -> float:
        (sl, _, kal, _, _), (st, _, kat, _, _) = self._two_shapes(u, n, max(self.rtol, 1e-12))
        return float(_simpson((kal - self.phi) ** 2, sl) + _simpson((kat - self.phi) ** 2, st))
