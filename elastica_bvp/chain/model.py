"""The paper's discrete arch (Sec. II A): a chain of N nodes, its energy and forces.

Units: L = B = 1, mass per length rho = 1, so time is in L^2 sqrt(rho/B). The
arch s in [-1, 1] is cut into N - 1 segments of rest length a = 2/(N - 1):

* stretching: stiff springs, (k_s/2) sum (l_j - a)^2 with k_s = EA/a, EA in B/L^2
  (``stretch``); the exact elastica is the limit EA -> inf;
* bending: (1/2a) sum (psi_i - psi_0)^2 over interior nodes, psi_i the clockwise
  turning angle between neighbouring segments and psi_0 = a Phi the natural one;
  the end nodes carry no bending term, so the ends are moment-free;
* substrate: harmonic repulsion (k_w/2) min(y, 0)^2 on every node;
* self-avoidance: harmonic repulsion (k_c/2) (d0 - d)^2 between nodes at distance
  d < d0 that are at least three apart along the chain, d0 = a (or 0.9 times the
  closest such pair of the stress-free arch, if nearer); only where it can happen.

Positions are complex numbers z = x + i y. Both stretching and bending act along
segments, so all elastic forces come from one segment vector T_j (the tension
plus the bending couple's shear) and F_k = T_k - T_(k-1): one pass, vectorised.
"""
from __future__ import annotations

import math

import numpy as np


class Chain:
    """Geometry and forces of the discrete arch."""

    def __init__(self, phi: float, n: int, stretch: float, wall: float | None = None,
                 self_contact: bool = False):
        if n < 5 or n % 2 == 0:
            raise ValueError(f"chain.nodes must be odd and >= 5 (a node at the centre), got {n}")
        self.phi, self.n = phi, n
        self.a = 2.0 / (n - 1)
        self.psi0 = self.a * phi
        self.ks = stretch / self.a
        self.kw = self.ks if wall is None else wall
        self.kc = self.ks
        self.mass = np.full(n, self.a)
        self.mass[[0, -1]] = self.a / 2
        self.self_contact = self_contact
        self._c = np.empty(n - 1)               # work arrays of elastic_forces
        self._F = np.empty(n, dtype=complex)
        if self_contact:
            i, j = np.triu_indices(n, k=3)
            self._pi, self._pj = i, j
            # contact radius: a, or less where the stress-free arch already has
            # non-neighbours nearer than a (a deep arch on few nodes: its ends)
            z0 = self.rest_shape()
            self.d0 = min(self.a, 0.9 * float(np.min(np.abs(z0[i] - z0[j]))))

    def rest_shape(self) -> np.ndarray:
        """The stress-free polygon: segment j's tangent is -Phi s_j at its midpoint s_j,
        starting at the left end on the substrate; symmetric about x = 0."""
        s_mid = -1.0 + (np.arange(self.n - 1) + 0.5) * self.a
        u = self.a * np.exp(-1j * self.phi * s_mid)
        z = np.concatenate([[0.0], np.cumsum(u)])
        return z - (z[0] + z[-1]) / 2     # ends at y = 0: the imaginary parts of u cancel

    # -- energy ------------------------------------------------------------------
    def turning(self, z):
        u = np.diff(z)
        return -np.angle(u[1:] * np.conj(u[:-1]))

    def bending_energy(self, z) -> float:
        return float(np.sum((self.turning(z) - self.psi0) ** 2) / (2 * self.a))

    def stretch_energy(self, z) -> float:
        return float(0.5 * self.ks * np.sum((np.abs(np.diff(z)) - self.a) ** 2))

    def energy(self, z) -> float:
        """Elastic energy, bending + stretching (units B/L)."""
        return self.bending_energy(z) + self.stretch_energy(z)

    # -- forces --------------------------------------------------------------------
    def elastic_forces(self, z, v=None, dashpot: float = 0.0) -> np.ndarray:
        """-grad of stretching + bending energy, as complex forces on the nodes;
        with velocities v, plus a Kelvin-Voigt dashpot of that coefficient on every
        spring (an along-segment force too: the same pass assembles it)."""
        u = z[1:] - z[:-1]
        l2 = u.real * u.real + u.imag * u.imag
        w = u[1:] * u[:-1].conjugate()
        m = (np.arctan2(-w.imag, w.real) - self.psi0) * (1.0 / self.a)   # bending moments
        c = self._c                            # dE_b / d(phi_j), phi_j = arg(u_j)
        c[0], c[-1] = m[0], -m[-1]
        np.subtract(m[1:], m[:-1], out=c[1:-1])
        k = self.ks * (1.0 - self.a / np.sqrt(l2))
        if dashpot:
            du = v[1:] - v[:-1]
            k = k + dashpot * (u.real * du.real + u.imag * du.imag) / l2
        T = (k + 1j * c / l2) * u
        F = self._F
        F[0] = T[0]
        np.subtract(T[1:], T[:-1], out=F[1:-1])
        F[-1] = -T[-1]
        return F.copy()

    def wall_forces(self, z) -> np.ndarray:
        """Normal force of the substrate on each node (>= 0, upward)."""
        return self.kw * np.maximum(-z.imag, 0.0)

    def contact_forces(self, z):
        """Self-avoidance forces and the closest approach of non-neighbours."""
        d = z[self._pi] - z[self._pj]
        r = np.abs(d)
        dmin = float(r.min())
        over = self.d0 - r
        hit = over > 0
        F = np.zeros(self.n, dtype=complex)
        if np.any(hit):
            f = self.kc * over[hit] * d[hit] / r[hit]
            i, j = self._pi[hit], self._pj[hit]
            F += np.bincount(i, f.real, self.n) + 1j * np.bincount(i, f.imag, self.n)
            F -= np.bincount(j, f.real, self.n) + 1j * np.bincount(j, f.imag, self.n)
        return F, dmin

    # -- time step --------------------------------------------------------------------
    def stable_dt(self, cfl: float = 0.5) -> float:
        """A time step below the explicit stability limit 2/omega_max, by Gershgorin on
        the stiffness: stretching 4 k_s, the wall k_w, bending 16/a^3 per node."""
        k = 4 * self.ks + self.kw + 16.0 / self.a ** 3 + (2 * self.kc if self.self_contact else 0)
        return cfl * 2.0 / math.sqrt(k / float(self.mass.min()))
