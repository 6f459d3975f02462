"""Values carried with their gradients in the unknowns (forward mode).

A held contact's pieces of rod feed each other: one piece's end state is the
next one's start, its length an unknown or a difference of unknowns, its force
the contact's push turned by an angle another piece returns. Each quantity is
held as a *jet* (``Jet``): its value and its gradient in the unknowns u, with
the arithmetic of the chain rule; a shot turns its inputs' jets into its
outputs' by its variational derivative (``shoot``). One shot per piece gives
the Jacobian that central differences took 2 n + 1 evaluations of every
piece for (n unknowns).
"""
from __future__ import annotations

import numpy as np

from . import ode


class Jet:
    """A value and its gradient in the unknowns. numpy defers to its operators
    (``__array_ufunc__ = None``), so a numpy float and a jet make a jet."""

    __slots__ = ("v", "g")
    __array_ufunc__ = None

    def __init__(self, v, g):
        self.v, self.g = float(v), g

    def __float__(self):
        return self.v

    def __add__(self, o):
        return Jet(self.v + o.v, self.g + o.g) if isinstance(o, Jet) else Jet(self.v + o, self.g)

    __radd__ = __add__

    def __neg__(self):
        return Jet(-self.v, -self.g)

    def __sub__(self, o):
        return self + (-o)

    def __rsub__(self, o):
        return (-self) + o

    def __mul__(self, o):
        if isinstance(o, Jet):
            return Jet(self.v * o.v, self.v * o.g + o.v * self.g)
        return Jet(self.v * o, self.g * o)

    __rmul__ = __mul__


def variables(u) -> list:
    """The unknowns' own jets: u_i with the unit gradient e_i."""
    u = np.asarray(u, dtype=float)
    e = np.eye(len(u))
    return [Jet(x, e[i]) for i, x in enumerate(u)]


def _parts(x, n: int):
    return (x.v, x.g) if isinstance(x, Jet) else (float(x), np.zeros(n))


def cos(a: Jet) -> Jet:
    return Jet(np.cos(a.v), -np.sin(a.v) * a.g)


def sin(a: Jet) -> Jet:
    return Jet(np.sin(a.v), np.cos(a.v) * a.g)


def values(obs: dict) -> dict:
    return {k: float(v) for k, v in obs.items()}


def gradients(obs: dict, n: int) -> dict:
    return {k: v.g if isinstance(v, Jet) else np.zeros(n) for k, v in obs.items()}


def shoot(model, seg, q, rtol, method, length=None, theta_end=None) -> list:
    """A segment shot by ``model._shoot`` (its counts, tightening and refusals),
    with its start state as four jets: theta, kappa, x, z at the load end,
    relative to the shot's end, as ``ode.Shot.y0``.

    ``q`` are the end's free parameter and the force (f_x, f_y), jets or
    numbers, as ``ode.shoot`` takes them. ``length``, where given, is the jet of
    the segment's length (``seg.length`` is its value): the end state fixed, a
    longer segment moves the start back along the flow, d y0 / d length =
    -rhs(y0). ``theta_end``, where given, is the jet of a clamped-type end's
    angle (``seg.free == "kappa"``): by the elastica's invariance under a
    rotation (theta -> theta + a with the force turned by -a, so that the shape
    turns by a), d y0 / d theta_end = (1, 0, z, -x) - f_y d/df_x + f_x d/df_y.
    """
    n = next(len(j.g) for j in (*q, length, theta_end) if isinstance(j, Jet))
    parts = [_parts(j, n) for j in q]
    qv = np.array([p[0] for p in parts])
    shot = model._shoot(seg, qv, rtol, method)
    y, d = shot.y0, shot.dy0
    G = d @ np.vstack([p[1] for p in parts])
    fx, fy = qv[1], qv[2]
    if length is not None:
        G -= np.outer(ode.rhs(0.0, y, fx, fy), length.g)
    if theta_end is not None:
        rot = np.array([1.0, 0.0, y[3], -y[2]]) - fy * d[:, 1] + fx * d[:, 2]
        G += np.outer(rot, theta_end.g)
    return [Jet(y[i], G[i]) for i in range(4)]
