"""A collocation corrector for pseudo-arclength continuation, on scipy's solve_bvp.

solve_bvp's boundary function sees only the end values and the unknown
parameters, so the arclength constraint must live there: it is written on
the *scalar unknowns* ``u = select(ya, yb, p)``. That is a constraint on the
solution whenever those scalars determine it (for an initial-value-unique
ODE, the state at one end plus the parameters do); the caller guarantees it.

Mesh management: solve_bvp only ever adds nodes. After each converged
correction the mesh is rebuilt by equidistributing the residual (``remesh``):
the node count follows what the solution needs, shrinking as well as growing,
instead of growing with every step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_bvp

# solve_bvp's residual on an interval of width h scales as h^3 (observed: its
# node count grows ~100x from tol 1e-4 to 1e-10). The next mesh aims each
# interval at TARGET * tol, so that the next solve rarely needs to refine.
TARGET = 0.3
MAX_WIDEN = 2.0  # an interval grows at most this much per remesh: stay cautious
MIN_NODES = 11
MAX_NODES = 20000


@dataclass
class BVP:
    """A two-point BVP with k unknown parameters, for the corrector.

    ``bc(ya, yb, p)`` returns the n + k - 1 physical conditions and
    ``bc_jac`` their derivatives (dya, dyb, dp); ``select(ya, yb, p)`` the
    scalar unknowns u (length m), ``select_jac`` its constant derivatives, and
    ``p_from_u`` the parameters' part of u (the guess for p).
    """

    fun: object
    fun_jac: object
    bc: object
    bc_jac: object
    select: object
    select_jac: object
    p_from_u: object


class Corrector:
    """Holds the mesh and recent solutions between corrections."""

    def __init__(self, bvp: BVP, x0, y0, tol: float):
        self.bvp, self.tol = bvp, tol
        self.x = np.asarray(x0, dtype=float)
        self._recent = []        # (u, sol) of recent converged corrections
        self._y0 = np.asarray(y0, dtype=float)

    def guess(self, u_pred):
        """Mesh and initial guess from the stored solution nearest to u_pred."""
        if not self._recent:
            return self.x, self._y0
        u, sol = min(self._recent, key=lambda r: np.linalg.norm(r[0] - u_pred))
        return self.x, sol.sol(self.x)

    def solution_at(self, u):
        """The stored solve_bvp solution whose scalar unknowns are exactly u, or None."""
        match = [sol for v, sol in self._recent if np.array_equal(v, u)]
        return match[-1] if match else None

    def correct(self, u_pred, t, scale):
        """Solve the BVP with the arclength row t.((u - u_pred)/scale) = 0."""
        b = self.bvp
        Ja, Jb, Jp = b.select_jac()
        scale = np.asarray(scale, dtype=float)

        def bc(ya, yb, p):
            u = b.select(ya, yb, p)
            return np.append(b.bc(ya, yb, p), t @ ((u - u_pred) / scale))

        def bc_jac(ya, yb, p):
            da, db, dp = b.bc_jac(ya, yb, p)
            w = t / scale
            return (np.vstack([da, w @ Ja]), np.vstack([db, w @ Jb]), np.vstack([dp, w @ Jp]))

        x, y = self.guess(u_pred)
        p0 = b.p_from_u(u_pred)
        sol = solve_bvp(b.fun, bc, x, y, p=p0, fun_jac=b.fun_jac, bc_jac=bc_jac,
                        tol=self.tol, bc_tol=self.tol, max_nodes=MAX_NODES)
        if sol.status != 0:
            return None
        u = b.select(sol.y[:, 0], sol.y[:, -1], sol.p)
        rms = float(np.max(sol.rms_residuals))
        self._recent = (self._recent + [(u, sol)])[-8:]
        self.x = remesh(sol.x, sol.rms_residuals, self.tol)
        return u, {"iters": sol.niter, "nodes": len(sol.x), "mesh_rms": rms}


def remesh(x, rms, tol):
    """A new mesh whose intervals should each have residual ~ TARGET * tol.

    With r_i ~ c_i h_i^3, the wanted width is h_i (TARGET tol / r_i)^(1/3); the
    new nodes follow the cumulative density 1/width (piecewise constant).
    """
    h = np.diff(x)
    r = np.maximum(np.asarray(rms, dtype=float), 1e-300)
    want = np.minimum(h * (TARGET * tol / r) ** (1.0 / 3.0), MAX_WIDEN * h)
    dens = 1.0 / want
    cum = np.concatenate([[0.0], np.cumsum(dens * h)])
    n = int(np.clip(np.ceil(cum[-1]), MIN_NODES - 1, MAX_NODES - 1))
    return np.interp(np.linspace(0.0, cum[-1], n + 1), cum, x)


def defect(fun, sol, p, rtol: float = 1e-13) -> float:
    """Independent check of a collocation solution by multiple shooting.

    Every mesh interval [x_i, x_i+1] is integrated afresh (DOP853, all intervals
    at once as one system on a common unit interval) from the collocation value
    at x_i, and compared with the collocation value at x_i+1. The defect per unit
    length is made relative to 1 + |f| as solve_bvp makes its own residual, so
    the number is comparable with ``mesh_rms`` and with tol. Short intervals keep
    it well conditioned where single shooting over the whole rod is not (large
    forces amplify errors like exp(sqrt(f) L)).
    """
    from scipy.integrate import solve_ivp
    x, y = sol.x, sol.y
    h = np.diff(x)
    n, m = y.shape[0], len(h)
    ya = y[:, :-1]

    def rhs(tau, Y):
        Z = Y.reshape(n, m)
        return (fun(x[:-1] + tau * h, Z, p) * h).ravel()

    out = solve_ivp(rhs, (0.0, 1.0), ya.ravel(), method="DOP853", rtol=rtol, atol=rtol)
    if out.status != 0:
        return float("inf")
    d = np.abs(out.y[:, -1].reshape(n, m) - y[:, 1:]) / h
    f = np.abs(fun(x, y, p))
    scale = 1.0 + np.maximum(f[:, :-1], f[:, 1:])
    return float(np.max(d / scale))
