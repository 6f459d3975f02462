"""A full arch whose spring end rolls: its tip lifts, and the spring pulls it.

A spring end (paper Eq. 19) is a unilateral tip held horizontally by a linear
spring, f_x = -k dx, on a frictionless substrate. When folding brings its
tangent down to the substrate (theta_end = pi in the end's frame), it cannot
roll as a friction end does, with a force-free tail: the spring is attached to
the tip. So the tip lifts, and the rod touches the substrate at a rolling
contact s_c behind it, where theta = pi. The contact is frictionless and
carries the vertical force f_y alone; the spring's force f_x acts at the tip,
in the air. Two pieces of rod carry force:

* the *tail*, from the tip (moment-free: kappa = phi; its angle ``theta_tip``
  an unknown) under (f_x, 0), to the contact, where theta = pi;
* the *loaded segment*, from the contact (theta = pi, the tail's curvature
  there, continuous: a point force carries no moment) under (f_x, f_y), to
  the load point.

Unknowns: the full arch's (full_arch.py, one piece per end), the end's q being
the loaded length s_c (as for a rolling end), with each spring tail's
``theta_tip`` before the control (the right end's first). Each adds one
equation, theta = pi where the tail meets the substrate (among the full arch's
matching conditions, ``cut_<i>``). The spring acts on the tip, so the end's
``dx`` is the tip's (no rolling anchor: the contact slides freely), and its
condition is the spring's, f_x + k dx = 0.

The contact rolls back to the tip where s_c returns to the end's length
(``unroll``); there theta_tip = pi and the end stands on its tip again. On a
symmetric scene the half arch hands over to this model with both ends rolled
(``from_half``): the full arch's bordered determinant then watches for a
sidesway, which the half arch's antisymmetric check cannot see in this
geometry. The Jacobian is the chain rule through the shots (jets.py).
"""
from __future__ import annotations

import numpy as np

from . import jets
from .arch import Segment, recast, rolled_substrate_gap
from .full_arch import ENDS, FullArch
from .tip_on_tail import IDX, S_TIP, arcs_from_load, at_tip


class FullArchSpringTail(FullArch):
    # -- the unknowns ------------------------------------------------------------------
    def _tails(self):
        """The spring tails in the order of their theta_tip unknowns."""
        return [e for e in ("right", "left") if e in self.spring_tails]

    def _tip_index(self, end) -> int:
        return 7 + self._tails().index(end)

    def _rescale(self):
        super()._rescale()
        self._extra_scales(self.spring_tails, [self.ang], [self.ang])

    def for_large_forces(self, u):
        return None      # each of its pieces of rod is shot whole

    def _cut_slices(self):
        """The paired unknowns beyond the ends' own: both tails' theta_tip."""
        return self._paired_slices(self.spring_tails, 1)

    # -- the transitions ---------------------------------------------------------------
    @classmethod
    def rolled(cls, full, u, end):
        """The arch ``full`` (a full arch of one piece per end, or this model) with its
        spring end ``end`` rolled at its tip: s_c = its length, theta_tip = pi."""
        if full.pieces > 1:
            full, u = full.with_pieces(u, 1)
        new = recast(full, cls, rolling_ends=full.rolling_ends | {end},
                     spring_tails=getattr(full, "spring_tails", frozenset()) | {end})
        v = np.array(u, dtype=float)
        v[IDX[end]] = full.seg[end].length
        tips = {e: float(v[full._tip_index(e)]) for e in getattr(full, "spring_tails", ())}
        tips[end] = np.pi
        v = np.concatenate([v[:7], [tips[e] for e in new._tails()], v[-1:]])
        return new, v

    def switch_rolling(self, u, end):
        """A spring tail unrolls to its tip standing (theta_end = theta_tip = pi); the
        model's other ends switch as the full arch's do."""
        if end not in self.spring_tails:        # (a spring end rolls by ``rolled``)
            return super().switch_rolling(u, end)
        rest = self.spring_tails - {end}
        v = np.array(u, dtype=float)
        v[IDX[end]] = float(u[self._tip_index(end)])
        tips = [float(u[self._tip_index(e)]) for e in self._tails() if e != end]
        v = np.concatenate([v[:7], tips, v[-1:]])
        if rest:
            return recast(self, type(self), rolling_ends=self.rolling_ends - {end},
                          spring_tails=rest), v
        new = recast(self, FullArch, rolling_ends=self.rolling_ends - {end})
        new.__dict__.pop("spring_tails", None)
        return new, v

    # -- the mechanics -----------------------------------------------------------------
    def _tail_piece(self, end, U):
        """The tail (from the tip to the contact), its start and its length, in u or
        its jets (jets.py): moment-free at the tip, under the spring's (f_x, 0)."""
        k = IDX[end]
        length = self.seg[end].length - U[k]
        return (Segment(self.phi, float(length), self.supports[end]),
                [U[self._tip_index(end)], U[k + 1], 0.0], length)

    def _tail_shots(self, end, U, rtol, method):
        """The jets (jets.py) of the tail's and the loaded segment's start states: the
        contact relative to the tip, and the load point relative to the contact."""
        k = IDX[end]
        seg, q, length = self._tail_piece(end, U)
        tail = jets.shoot(self, seg, q, rtol, method, length=length)
        load = jets.shoot(self, Segment(self.phi, float(U[k]), self.supports[end],
                                        free="kappa", theta_end=np.pi),
                          [tail[1], U[k + 1], U[k + 2]], rtol, method, length=U[k])
        return tail, load

    def _end_shot(self, end, u, rtol, method):
        """As the full arch's: the state at the load point, theta and kappa, and x
        relative to the tip (the spring's point), z relative to the contact (on the
        substrate); its gradient; and the condition theta = pi at the contact."""
        if end not in self.spring_tails:
            return super()._end_shot(end, u, rtol, method)
        tail, load = self._tail_shots(end, jets.variables(u), rtol, method)
        y = [load[0], load[1], tail[2] + load[2], load[3]]
        return (np.array([float(j) for j in y]), np.vstack([j.g for j in y]),
                [(float(tail[0]) - np.pi, tail[0].g)], 0.0)

    def _evaluate(self, u, rtol, method=None):
        obs, g = super()._evaluate(u, rtol, method)
        for end in self.spring_tails:
            obs[f"theta_end_{end}"] = float(u[self._tip_index(end)])
            obs[f"kappa_end_{end}"] = self.phi
            obs[f"s_contact_{end}"] = float(u[IDX[end]])
        return obs, g

    def _equations(self, obs, g):
        return super()._equations(obs, g) + [
            (obs[f"cut_{i}"], g[f"cut_{i}"]) for i in range(len(self.spring_tails))]

    # -- shapes, gaps, energy ----------------------------------------------------------
    def _kappa_contact(self, end, u) -> float:
        """The curvature at the contact: the tail's, one shot of it alone (no jets:
        the gaps and the shapes need no gradient, nor the loaded segment's shot)."""
        seg, q, _ = self._tail_piece(end, [float(v) for v in u])
        return float(self._shoot(seg, q, self.rtol).y0[1])

    def _segment_for(self, end, u):
        if end not in self.spring_tails:
            return super()._segment_for(end, u)
        k = IDX[end]
        return (Segment(self.phi, float(u[k]), self.supports[end], free="kappa",
                        theta_end=np.pi),
                np.array([self._kappa_contact(end, u), u[k + 1], u[k + 2]], dtype=float))

    def _tail_shape(self, end, u, n, rtol):
        """s (from the contact), theta, kappa, x, z (from the contact) of the tail."""
        seg, q, _ = self._tail_piece(end, u)
        m = max(5, 2 * int(n * seg.length / 2) + 3)
        s, th, ka, x, z = seg.shape([float(v) for v in q], rtol, m, self.shots)
        return s, th, ka, x - x[0], z - z[0]

    def _arm(self, end, u, n, rtol, obs):
        if end not in self.spring_tails:
            return super()._arm(end, u, n, rtol, obs)
        s, th, ka, x, z = self._loaded_shape(end, u, rtol, n)
        st, tht, _, xt, zt = self._tail_shape(end, u, n, rtol)
        # the contact's abscissa (the end's frame): the tip's, plus the contact's offset
        x_tip = self.x0 + obs[f"dx_{end}"]
        x_c = x_tip - xt[-1]
        return (np.concatenate([s, s[-1] + st[1:]]), np.concatenate([th, tht[1:]]),
                x_c + np.concatenate([x, xt[1:]]), np.concatenate([z, zt[1:]]))

    def _arm_substrate_gap(self, end, u, s, th, z):
        if end not in self.spring_tails:
            return super()._arm_substrate_gap(end, u, s, th, z)
        # tangent at the contact, the rod rising as kappa_c (s - s_c)^2 / 2 on both
        # sides: the loaded segment toward the load point, the tail toward the tip
        s_c = float(u[IDX[end]])
        return (rolled_substrate_gap(s, z, s_c, self._kappa_contact(end, u)),
                np.ones(len(s), dtype=bool))

    def energy(self, u, n: int = 401) -> float:
        from .half_arch import _simpson
        e = super().energy(u, n)
        for end in self.spring_tails:
            s, _, ka, _, _ = self._tail_shape(end, u, n, max(self.rtol, 1e-12))
            e += 0.5 * _simpson((ka - self.phi) ** 2, s)
        return float(e)

    def as_collocation(self, u):   # pragma: no cover - guarded by the protocol
        raise ValueError("collocation does not follow a rolled spring end")


class FullArchSpringTipsTouching(FullArchSpringTail):
    """Both spring tails' tips meet on the axis of a symmetric arch and push on each
    other. By symmetry the push N is horizontal and the tips stay on the axis, at
    the same height: each end's tip is held at dx = -x0 (mode ``stuck``), and the
    tip's horizontal force f_x is its spring's, k x0, plus the push,
    N = f_x + k dx >= 0 (``N_contact``). The tips separate where N returns to zero
    (``ends_separate``). The model holds only the symmetric state: a branch point
    on it stops the run (contact_rules.py), since off the mirror image the tips
    would no longer meet. The self gap leaves out each arm's last S_TIP, where the
    tips touch."""

    TOUCH = "tips"

    @classmethod
    def start(cls, full, u, where):
        """At a located self contact of a symmetric arch with both ends' spring tails
        rolled, where the two tips meet: this model at N = 0 and its unknowns (the
        same), or None."""
        if (not isinstance(full, FullArchSpringTail) or isinstance(full, cls)
                or full.spring_tails != frozenset(ENDS) or not full.symmetric_scene
                or not full.is_mirror_symmetric(u, max(1e-6, 100 * full.tol))):
            return None
        s_from = arcs_from_load(full, where)
        if not all(at_tip(full, s_from[e], e) for e in ENDS):
            return None
        obs = full.observe(u)
        new = recast(full, cls).with_modes({e: "stuck" for e in ENDS},
                                           {e: obs[f"dx_{e}"] for e in ENDS})
        return new, np.array(u, dtype=float)

    def released(self, u):
        """At N = 0: the spring tails free again (the springs' own law), the same state."""
        free = recast(self, FullArchSpringTail).with_modes({e: "spring" for e in ENDS})
        return free, np.array(u, dtype=float)

    def push(self, u) -> float:
        return float(self.observe(u)["N_contact"])

    def _evaluate(self, u, rtol, method=None):
        obs, g = super()._evaluate(u, rtol, method)
        k = self.supports["right"].k
        obs["N_contact"] = obs["fx_right"] + k * obs["dx_right"]
        g["N_contact"] = g["fx_right"] + k * g["dx_right"]
        return obs, g

    def _self_gap_arm(self, end, s, th, x, z):
        keep = s <= self.seg[end].length - S_TIP      # the tips touch there
        return super()._self_gap_arm(end, s[keep], th[keep], x[keep], z[keep])
