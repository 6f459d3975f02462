"""The symmetric arch, solved on its right half (theta(0) = 0 at the indenter).

Unknowns ``u = (theta_L, f_x, f_y, lam)``: the end's tangent angle, the
substrate's force on the right end, and the control ``lam`` (dy under
displacement control, P = 2 f_y under force control). The three equations:

    theta(0; q) = 0                       symmetry at the indented point
    support condition (supports.py)      one per mode of the end
    dy(q) - lam = 0   or   2 f_y - lam    the control

``q = (theta_L, f_x, f_y)`` fixes the whole shape through the initial-value
problem from the moment-free end, so an arclength constraint on u alone is a
constraint on the solution: this is why the scalar unknowns suffice.

Geometry: the undeformed half arch spans ``x0 = sin(phi)/phi`` and rises
``h = (1 - cos phi)/phi``; ``dx`` is the outward displacement of the end and
``dy`` the drop of the indented point (paper Eqs. 1-2).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import ode
from .supports import Support

DISPLACEMENT, FORCE = "displacement", "force"


def integrator_rtol(tol: float) -> float:
    """Integration tolerance for a requested tol: 100x tighter, so that the
    integration error does not count against the corrector's tolerance; not
    below DOP853's floor of 100 machine epsilons."""
    return max(1e-2 * tol, 3e-14)


class HalfArch:
    """Physics of the half arch for one support mode; a problem for the engine.

    Corrected by Newton on the shooting map (``method = "shooting"``).
    """

    method = "shooting"

    def __init__(self, phi: float, support: Support, control: str, tol: float,
                 mode: str, dx_stick: float = 0.0):
        self.phi, self.support, self.control, self.tol = phi, support, control, tol
        self.mode, self.dx_stick = mode, dx_stick
        self.x0 = np.sin(phi) / phi
        self.h = (1.0 - np.cos(phi)) / phi
        self.rtol = integrator_rtol(tol)
        # Typical sizes, so that one tol means the same for every unknown and
        # shallow arches (phi -> 0) are as well scaled as deep ones: angles
        # ~ min(phi, 1), displacements ~ the height h (dy <= h), forces ~ a
        # tenth of the linear pinned stiffness times h.
        from ..linear import K_pin   # linear theory sits beside, not above, physics
        ang, a = min(phi, 1.0), self.h
        f = 0.1 * float(K_pin(phi)) * a
        lam = a if control == DISPLACEMENT else 2 * f
        self.scale = np.array([ang, f, f, lam])
        horiz = a if mode == "stuck" else (f * (1 + support.k * a / f) if mode == "spring" else f)
        self.residual_scale = np.array([ang, horiz, lam])
        self._cache = {}

    def with_mode(self, mode: str, dx_stick: float = 0.0) -> "HalfArch":
        return HalfArch(self.phi, self.support, self.control, self.tol, mode, dx_stick)

    def as_collocation(self, u) -> "HalfArchCollocation":
        """The same problem corrected by collocation, seeded with the solution at u."""
        from ..numerics.collocation import Corrector
        s, th, x, z = ode.shape(self.phi, u[:3], rtol=self.rtol, n=201)
        kappa = np.gradient(th, s)
        kappa[-1] = self.phi
        new = HalfArchCollocation(self.phi, self.support, self.control, self.tol, self.mode,
                                  self.dx_stick)
        new.corrector = Corrector(new._bvp, s, np.vstack([th, kappa, x, z]), self.tol)
        return new

    def undeformed(self) -> np.ndarray:
        return np.array([self.phi, 0.0, 0.0, 0.0])

    # -- evaluation --------------------------------------------------------
    def evaluate(self, u, rtol: float | None = None):
        """Observables and their gradients in u at the point u."""
        rtol = self.rtol if rtol is None else rtol
        key = (tuple(np.asarray(u, dtype=float)), rtol)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        shot = ode.shoot(self.phi, u[:3], rtol)
        y0, d0 = shot.y0, shot.dy0
        obs = {"theta0": y0[0], "theta_L": u[0], "fx": u[1], "fy": u[2],
               "dx": -y0[2] - self.x0, "dy": self.h - y0[3], "P": 2.0 * u[2], "lam": u[3]}
        obs = {k: float(v) for k, v in obs.items()}
        g = {"theta0": np.append(d0[0], 0.0), "fx": np.array([0.0, 1.0, 0.0, 0.0]),
             "fy": np.array([0.0, 0.0, 1.0, 0.0]), "dx": np.append(-d0[2], 0.0),
             "dy": np.append(-d0[3], 0.0), "lam": np.array([0.0, 0.0, 0.0, 1.0])}
        g["P"] = 2.0 * g["fy"]
        out = (obs, g, shot.nfev)
        if len(self._cache) > 64:
            self._cache.clear()
        self._cache[key] = out
        return out

    def residual_jacobian(self, u, rtol: float | None = None):
        obs, g, _ = self.evaluate(u, rtol)
        h, dh = self.support.condition(self.mode, obs, g, self.dx_stick)
        c = "dy" if self.control == DISPLACEMENT else "P"
        G = np.array([obs["theta0"], h, obs[c] - obs["lam"]])
        J = np.vstack([g["theta0"], dh, g[c] - g["lam"]])
        return G, J

    def verified_residual(self, u) -> float:
        """Residual re-evaluated by an independent, 100x tighter integration."""
        G, _ = self.residual_jacobian(u, rtol=max(self.rtol * 1e-2, 3e-14))
        return float(np.max(np.abs(G / self.residual_scale)))

    def observe(self, u) -> dict:
        return dict(self.evaluate(u)[0])

    def gradient(self, u, name: str) -> np.ndarray:
        """d(name)/du, for events that need a rate along the tangent."""
        return self.evaluate(u)[1][name]

    def contact_gaps(self, u, n: int = 121):
        """Signed gaps, both > 0 while the arch is clear of contact:

        * ``self``: min over s of x(s)/s, the distance of the half arch from the
          symmetry axis (where its mirror image lies) relative to s; it tends to
          1 at s = 0 and equals the ends' half gap at s = 1;
        * ``substrate``: min over s of y(s)/(1 - s); it tends to sin(theta_L)
          at the end.
        """
        s, th, x, z = ode.shape(self.phi, u[:3], rtol=self.rtol, n=n)
        xe = self.x0 + float(self.observe(u)["dx"])
        xa = xe + x
        with np.errstate(divide="ignore", invalid="ignore"):
            gx = np.where(s > 0, xa / np.where(s > 0, s, 1.0), 1.0)
            gz = np.where(s < 1, z / np.where(s < 1, 1.0 - s, 1.0), np.sin(th[-1]))
        return {"self": float(np.min(gx)), "substrate": float(np.min(gz))}

    def shape(self, u, n: int = 101):
        """Full arch (mirror of the half) in substrate coordinates: x, y arrays."""
        s, th, x, z = ode.shape(self.phi, u[:3], rtol=max(self.rtol, 1e-10), n=n)
        xe = self.x0 + float(self.observe(u)["dx"])    # right end's abscissa
        xr, yr = xe + x, z                               # end at (xe, 0)
        return np.concatenate([-xr[::-1], xr[1:]]), np.concatenate([yr[::-1], yr[1:]])


@lru_cache(maxsize=None)
def height(phi: float) -> float:
    """Height of the indented point above the substrate, (1 - cos phi)/phi."""
    return (1.0 - np.cos(phi)) / phi


class HalfArchCollocation(HalfArch):
    """The same half arch, corrected by collocation (scipy's solve_bvp).

    State (theta, kappa, x, z) on s in [0, 1] with x, z measured from the end,
    parameters p = (f_x, f_y, lam). Tangents and event rates still come from
    the variational equations of the shooting map at the converged point: they
    steer the predictor only, the corrector alone fixes each point.
    """

    method = "collocation"

    def __init__(self, *args, corrector=None, **kw):
        super().__init__(*args, **kw)
        from ..numerics.collocation import BVP, Corrector
        self._bvp = BVP(self._fun, self._fun_jac, self._bc, self._bc_jac,
                        lambda ya, yb, p: np.array([yb[0], p[0], p[1], p[2]]),
                        self._select_jac, lambda u: np.asarray(u[1:4], dtype=float))
        if corrector is None:
            # the stress-free arc on a mesh fine enough for 4th-order collocation at tol
            n = int(min(400, max(21, 4.0 / self.tol ** 0.25)))
            s = np.linspace(0.0, 1.0, n)
            y0 = np.vstack([self.phi * s, np.full_like(s, self.phi),
                            (np.sin(self.phi * s) - np.sin(self.phi)) / self.phi,
                            (np.cos(self.phi * s) - np.cos(self.phi)) / self.phi])
            corrector = Corrector(self._bvp, s, y0, self.tol)
        corrector.bvp = self._bvp
        self.corrector = corrector

    def with_mode(self, mode, dx_stick=0.0):
        return HalfArchCollocation(self.phi, self.support, self.control, self.tol, mode,
                                   dx_stick, corrector=self.corrector)

    def correct(self, u_pred, t, tol):
        return self.corrector.correct(u_pred, t, self.scale)

    # -- the BVP ---------------------------------------------------------------
    @staticmethod
    def _fun(s, y, p):
        return ode.rhs(s, y, p[0], p[1])

    @staticmethod
    def _fun_jac(s, y, p):
        th = y[0]
        c, sn = np.cos(th), np.sin(th)
        m = y.shape[1]
        dfdy = np.zeros((4, 4, m))
        dfdy[0, 1] = 1.0
        dfdy[1, 0] = p[0] * c - p[1] * sn
        dfdy[2, 0] = -sn
        dfdy[3, 0] = -c
        dfdp = np.zeros((4, 3, m))
        dfdp[1, 0] = sn
        dfdp[1, 1] = c
        return dfdy, dfdp

    def _obs_z(self, ya, yb, p):
        """Observables and their gradients in z = (ya, yb, p) (11 entries)."""
        e = np.eye(11)
        obs = {"fx": p[0], "fy": p[1], "dx": -ya[2] - self.x0, "dy": self.h - ya[3],
               "P": 2 * p[1], "lam": p[2]}
        g = {"fx": e[8], "fy": e[9], "dx": -e[2], "dy": -e[3], "P": 2 * e[9], "lam": e[10]}
        return obs, g

    def _bc(self, ya, yb, p):
        obs, g = self._obs_z(ya, yb, p)
        h, _ = self.support.condition(self.mode, obs, g, self.dx_stick)
        c = "dy" if self.control == DISPLACEMENT else "P"
        return np.array([ya[0], yb[1] - self.phi, yb[2], yb[3], h, obs[c] - obs["lam"]])

    def _bc_jac(self, ya, yb, p):
        obs, g = self._obs_z(ya, yb, p)
        _, dh = self.support.condition(self.mode, obs, g, self.dx_stick)
        c = "dy" if self.control == DISPLACEMENT else "P"
        e = np.eye(11)
        rows = np.vstack([e[0], e[5], e[6], e[7], dh, g[c] - g["lam"]])
        return rows[:, :4], rows[:, 4:8], rows[:, 8:]

    @staticmethod
    def _select_jac():
        Ja, Jb, Jp = np.zeros((4, 4)), np.zeros((4, 4)), np.zeros((4, 3))
        Jb[0, 0] = 1.0
        Jp[1:, :] = np.eye(3)
        return Ja, Jb, Jp
