"""What the two collocation models share (half_arch.HalfArchCollocation and
full_arch_collocation.FullArchCollocation): a model whose points are fixed by
scipy's solve_bvp (numerics/collocation.py) instead of Newton on its shots.

A class that mixes it in, before its shooting model, provides ``_build_bvp``
(sets ``_bvp`` for its current modes), ``_fun`` and ``_bc``, and holds a
``corrector``. Tangents, events and shapes stay the shooting model's.
"""
from __future__ import annotations

import numpy as np


def first_mesh(tol):
    """A first mesh on [0, 1] fine enough for collocation at tol (its nodes then
    follow the solution: collocation.remesh)."""
    return np.linspace(0.0, 1.0, int(min(400, max(21, 4.0 / tol ** 0.25))))


class Collocated:
    method = "collocation"

    def with_modes(self, modes=None, dx_stick=None):
        new = super().with_modes(modes, dx_stick)
        new._build_bvp()            # the support conditions of the new modes
        return new

    def correct(self, u_pred, t, tol):
        # the corrector (its mesh and recent solutions) is shared by every copy of
        # the model; a copy made to probe other modes sets its own conditions on it,
        # so each correction puts this model's back first
        self.corrector.bvp = self._bvp
        return self.corrector.correct(u_pred, t, self.scale)

    def verified_residual(self, u) -> float:
        """Multiple-shooting defect of the collocation solution at u, and its
        boundary conditions: independent of the collocation, and well conditioned
        at the large forces where collocation is chosen (single shooting's
        re-check is not). See ``collocation.defect``."""
        from ..numerics.collocation import defect
        u = np.asarray(u, dtype=float)
        sol = self.corrector.solution_at(u)
        if sol is None:
            return super().verified_residual(u)
        bc = self._bc(sol.y[:, 0], sol.y[:, -1], sol.p)
        return max(defect(self._fun, sol, sol.p, rtol=max(self.rtol * 1e-2, 3e-14)),
                   float(np.max(np.abs(bc))))
