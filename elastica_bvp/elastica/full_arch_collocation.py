"""The full arch corrected by collocation (scipy's solve_bvp): the second method on
off-centre and unlike-ended scenes, as ``HalfArchCollocation`` is on the half arch.

Both rods are one boundary-value problem on tau in [0, 1]: the right rod's state
(theta, kappa, x, z) at s = (1 - s_e) tau from the load point, then the left
rod's at s = (1 + s_e) tau, each in its own frame (full_arch.py: the left one
mirrored), x and z measured from its end, under its own end force. Parameters
p = (f_x R, f_y R, f_x L, f_y L, x_p, lam). Thirteen conditions, and the
corrector's arclength row, make the 8 + 6 that solve_bvp needs:

    at each end (tau = 1): x = 0, z = 0, and kappa = phi (moment-free) or
        theta = its fixed angle (clamped)                            6
    at the load point (tau = 0): theta_R + theta_L = 0, kappa_R = kappa_L,
        z_R = z_L (both ends on the substrate)                       3
    control, the two ends' support conditions, the indenter's        4

These are FullArch's equations, written on the end values instead of on shots.
The unknowns u are the shooting model's, so tangents, events, shapes and
contact gaps come from the shooting map at the converged point, as on the half
arch: they steer and locate, the corrector alone fixes each point, and each
point's residual is the collocation's own multiple-shooting defect.

What it leaves out, and says so (runner.py): an end that rolls, a pressed or
lying hinge and an end that lifts off change the problem's conditions; the run
stops there (rolling and pressed geometry need ``method == "shooting"``).
"""
from __future__ import annotations

import numpy as np

from . import ode
from .arch import recast
from .collocated import Collocated, first_mesh
from .full_arch import FullArch

NZ = 22            # z = (ya (8), yb (8), p (6)): where the conditions' gradients live
IP = 16            # p's first index in z


class FullArchCollocation(Collocated, FullArch):
    def __init__(self, *args, corrector=None, **kw):
        super().__init__(*args, **kw)
        from ..numerics.collocation import Corrector
        self._build_bvp()
        if corrector is None:
            # both rods' stress-free arcs, from the load point out, on one mesh fine
            # enough for collocation at tol
            tau = first_mesh(self.tol)
            corrector = Corrector(self._bvp, tau, self._rest_state(tau), self.tol)
        self.corrector = corrector

    @classmethod
    def from_shooting(cls, model, u):
        """The shooting model's full arch at u, corrected by collocation from there
        on (a half-arch collocation run that sways onto the full arch at a branch
        point, a hand-back from the chain): its mesh and first guess the two rods'
        shapes at u. A model in a geometry the BVP does not hold (a rolling end, a
        pressed or lying hinge, a lifted end, rods in pieces) is returned as it is:
        only shooting follows it."""
        from ..numerics.collocation import Corrector
        if (model.rolling_ends or model.pressed_ends or model.lifted_end is not None
                or model.pieces != 1):
            return model
        new = recast(model, cls)
        new._build_bvp()
        tau = first_mesh(new.tol)
        rows = []
        for end in ("right", "left"):
            s, th, ka, x, z = model._loaded_shape(end, u, max(model.rtol, 1e-12), len(tau))
            rows += [np.interp(tau, s / model.seg[end].length, c) for c in (th, ka, x, z)]
        new.corrector = Corrector(new._bvp, tau, np.vstack(rows), new.tol)
        return new

    def _rest_state(self, tau):
        """(8, m) state of the stress-free arch: theta = phi s_abs, s_abs the arc
        coordinate from the centre, mirrored for the left rod; x, z from the end."""
        phi, out = self.phi, []
        for end, sign in (("right", 1.0), ("left", -1.0)):
            ln = self.seg[end].length
            s_abs = sign * self.s_e + ln * tau          # outward from the centre, in its frame
            th = phi * s_abs
            x = (np.sin(th) - np.sin(phi)) / phi
            z = (np.cos(th) - np.cos(phi)) / phi
            out += [th, np.full_like(tau, phi), x, z]
        return np.vstack(out)

    def _build_bvp(self):
        from ..numerics.collocation import BVP
        self._iq = {e: 0 if self.seg[e].free == "theta" else 1 for e in ("right", "left")}
        self._bvp = BVP(self._fun, self._fun_jac, self._bc, self._bc_jac, self._select,
                        self._select_jac, lambda u: np.asarray(u, dtype=float)[[1, 2, 4, 5, 6, 7]])

    # what the BVP does not hold: the one-foot, rolling and pressed geometries, and
    # multiple shooting (collocation's mesh follows large forces by itself)
    def can_lift(self, end) -> bool:
        return False

    _NO_LIFT = ("Collocation does not follow an end off the substrate (its conditions "
                "hold both feet down): solver.method = 'shooting' or 'auto' does.")

    def for_large_forces(self, u):
        return None

    # -- the BVP ---------------------------------------------------------------
    def _fun(self, tau, y, p):
        lr, ll = self.seg["right"].length, self.seg["left"].length
        return np.vstack([lr * ode.rhs(tau, y[:4], p[0], p[1]),
                          ll * ode.rhs(tau, y[4:], p[2], p[3])])

    def _fun_jac(self, tau, y, p):
        m = y.shape[1]
        dfdy, dfdp = np.zeros((8, 8, m)), np.zeros((8, 6, m))
        for k, (end, i) in enumerate((("right", 0), ("left", 4))):
            ln, fx, fy = self.seg[end].length, p[2 * k], p[2 * k + 1]
            c, sn = np.cos(y[i]), np.sin(y[i])
            dfdy[i, i + 1] = ln
            dfdy[i + 1, i] = ln * (fx * c - fy * sn)
            dfdy[i + 2, i] = -ln * sn
            dfdy[i + 3, i] = -ln * c
            dfdp[i + 1, 2 * k] = ln * sn
            dfdp[i + 1, 2 * k + 1] = ln * c
        return dfdy, dfdp

    def _obs_z(self, ya, yb, p):
        """The observables the conditions need, and their gradients in z."""
        e = np.eye(NZ)
        obs = {"fx_right": p[0], "fy_right": p[1], "fx_left": p[2], "fy_left": p[3],
               "x_p": p[4], "lam": p[5], "P": p[1] + p[3], "Q": p[2] - p[0],
               "dx_right": p[4] - ya[2] - self.x0, "dx_left": -(p[4] + ya[6]) - self.x0,
               "dy": self.z_p0 - ya[3]}
        g = {"fx_right": e[IP], "fy_right": e[IP + 1], "fx_left": e[IP + 2],
             "fy_left": e[IP + 3], "x_p": e[IP + 4], "lam": e[IP + 5],
             "P": e[IP + 1] + e[IP + 3], "Q": e[IP + 2] - e[IP],
             "dx_right": e[IP + 4] - e[2], "dx_left": -e[IP + 4] - e[6], "dy": -e[3]}
        return obs, g

    def _conditions(self, ya, yb, p):
        """The thirteen conditions as (value, gradient in z) pairs."""
        obs, g = self._obs_z(ya, yb, p)
        e = np.eye(NZ)
        rows = []
        for end, i in (("right", 0), ("left", 4)):
            j = 8 + i                                   # the end's values in z
            if self._iq[end] == 0:                      # moment-free: kappa = phi
                rows.append((yb[i + 1] - self.phi, e[j + 1]))
            else:                                       # clamped: its angle
                rows.append((yb[i] - self.seg[end].theta_end, e[j]))
            rows += [(yb[i + 2], e[j + 2]), (yb[i + 3], e[j + 3])]
        rows += [(ya[0] + ya[4], e[0] + e[4]), (ya[1] - ya[5], e[1] - e[5]),
                 (ya[3] - ya[7], e[3] - e[7]),
                 self.control_equation(obs, g),
                 self.end_condition("right", obs, g), self.end_condition("left", obs, g),
                 self.indenter_equation(obs, g)]
        return rows

    def _bc(self, ya, yb, p):
        return np.array([r[0] for r in self._conditions(ya, yb, p)], dtype=float)

    def _bc_jac(self, ya, yb, p):
        J = np.array([r[1] for r in self._conditions(ya, yb, p)], dtype=float)
        return J[:, :8], J[:, 8:16], J[:, 16:]

    def _select(self, ya, yb, p):
        """The shooting model's unknowns u from the BVP's end values."""
        return np.array([yb[self._iq["right"]], p[0], p[1], yb[4 + self._iq["left"]],
                         p[2], p[3], p[4], p[5]])

    def _select_jac(self):
        Ja, Jb, Jp = np.zeros((8, 8)), np.zeros((8, 8)), np.zeros((8, 6))
        Jb[0, self._iq["right"]] = 1.0
        Jb[3, 4 + self._iq["left"]] = 1.0
        for row, col in zip((1, 2, 4, 5, 6, 7), range(6)):
            Jp[row, col] = 1.0
        return Ja, Jb, Jp
