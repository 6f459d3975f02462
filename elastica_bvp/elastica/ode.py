"""The planar inextensible elastica of one rod segment, and its shooting map.

Units: L = B = 1. Arc length s runs from the indented point (s = 0) to an
end (s = 1) of the half arch. The state is ``y = (theta, kappa, x, z)``:

    theta' = kappa
    kappa' = f_x sin(theta) + f_y cos(theta)        (paper Eq. 5)
    x'     = cos(theta)
    z'     = -sin(theta)

``(f_x, f_y)`` is the substrate's force on the end at s = 1 (f_x > 0 outward),
constant along the segment since no load acts between s = 0 and s = 1; theta
is measured clockwise from +x, as in the paper. The end is moment-free:
``kappa(1) = phi`` (the natural curvature).

The shooting map goes from the end, where all but ``theta(1)`` is known,
back to the indented point, with its Jacobian in ``q = (theta_L, f_x, f_y)``.
Two independent methods compute it:

* ``"closed"``: the Jacobi-elliptic solution of pendulum.py, whose cost does
  not depend on the tolerance (the default wherever it vouches for itself);
* ``"integrate"``: DOP853 on the elastica and its variational equations, to
  ``rtol``. It takes over where the closed form refuses (the pendulum's
  separatrix), and it re-checks every reported point (``verified_residual``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from . import pendulum

try:   # the lean DOP853 reads scipy's coefficient tables from a private module
    from ..numerics import dop853
except ImportError:   # pragma: no cover - a scipy without them: solve_ivp does it all
    dop853 = None


def rhs(s, y, fx, fy):
    """Elastica right-hand side; y has shape (4,) or (4, m) (collocation)."""
    th, ka = y[0], y[1]
    c, sn = np.cos(th), np.sin(th)
    return np.array([ka, fx * sn + fy * c, c, -sn])


def _rhs_var(s, Y, fx, fy):
    """Elastica plus its variational equations in (theta_L, f_x, f_y)."""
    th, ka = Y[0], Y[1]
    c, sn = np.cos(th), np.sin(th)
    V = Y[4:].reshape(4, 3)
    dth = V[0]
    dV = np.empty((4, 3))
    dV[0] = V[1]
    dV[1] = (fx * c - fy * sn) * dth
    dV[1, 1] += sn
    dV[1, 2] += c
    dV[2] = -sn * dth
    dV[3] = -c * dth
    out = np.empty(16)
    out[:4] = (ka, fx * sn + fy * c, c, -sn)
    out[4:] = dV.ravel()
    return out


def _rhs_var_lean(Y, fx, fy):
    """_rhs_var with scalar trigonometry and slices: the same numbers, fewer temporaries."""
    th = Y[0]
    c, sn = math.cos(th), math.sin(th)
    out = np.empty(16)
    out[0] = Y[1]
    out[1] = fx * sn + fy * c
    out[2] = c
    out[3] = -sn
    dth = Y[4:7]
    out[4:7] = Y[7:10]
    np.multiply(fx * c - fy * sn, dth, out=out[7:10])
    out[8] += sn
    out[9] += c
    np.multiply(-sn, dth, out=out[10:13])
    np.multiply(-c, dth, out=out[13:16])
    return out


def _rhs_lean(Y, fx, fy):
    """rhs for one state, with scalar trigonometry (the verification shots)."""
    th = Y[0]
    c, sn = math.cos(th), math.sin(th)
    return np.array((Y[1], fx * sn + fy * c, c, -sn))


@dataclass(frozen=True)
class Shot:
    """End of one shooting integration from s = 1 back to s = 0.

    ``y0`` is the state at s = 0 relative to the end (x, z measured from the
    end's position), ``dy0`` its derivative with respect to
    ``(theta_L, f_x, f_y)``, shape (4, 3); ``nfev`` the right-hand-side count.
    """

    y0: np.ndarray
    dy0: np.ndarray
    nfev: int
    sol: object = None
    method: str = "integrate"


# DOP853 is the cheapest explicit pair at the tight tolerances we use; the
# problem is not stiff for the forces where shooting is chosen.
_METHOD = "DOP853"


def _end_state(phi: float, q, free: str, theta_end: float):
    """State at the end and the variational seed for the end's free parameter.

    A moment-free end (``free = "theta"``) has kappa = phi and an unknown angle
    q[0]; a clamped end (``free = "kappa"``) has the angle ``theta_end`` and an
    unknown curvature q[0] (its moment reaction is kappa - phi).
    """
    Y1 = np.zeros(16)
    if free == "theta":
        Y1[0], Y1[1] = q[0], phi
        Y1[4 + 0] = 1.0          # d theta(end) / d q0
    elif free == "kappa":
        Y1[0], Y1[1] = theta_end, q[0]
        Y1[4 + 3] = 1.0          # d kappa(end) / d q0
    else:
        raise ValueError(f"free must be 'theta' or 'kappa', got {free!r}")
    return Y1


RTOL_FLOOR = 3e-14    # DOP853's relative floor, about 100 machine epsilons


def tolerances(tol: float):
    """(rtol, atol) of an integration asked for to tol: both tol, except below
    DOP853's relative floor, where rtol stops at the floor and tol is kept as the
    absolute tolerance. Where a flow amplifies errors (large forces), the ones
    that matter come from components that start at or pass near zero (a lying
    rod's curvature at its contact, x and z at the end), and only the absolute
    part reaches them: a deep pinned arch at P ~ 300 re-checked at rtol = atol
    = 3e-14 reads 1e-8, at atol 1e-18 7e-10, and Radau at 1e-13 2e-10."""
    return max(tol, RTOL_FLOOR), tol


# "verify": integrate the state alone, for a residual (dy0 is NaN: no Jacobian)
METHODS = ("closed", "integrate", "verify")


def shoot(phi: float, q, rtol: float, dense: bool = False, length: float = 1.0,
          free: str = "theta", theta_end: float = 0.0, method: str = "closed") -> Shot:
    """Shoot a segment of the given length from its end back to the load point.

    q = (q0, f_x, f_y), q0 being the end's free parameter (see ``_end_state``).
    ``method = "closed"`` tries the closed form first and integrates only where
    it refuses; ``"integrate"`` always integrates. ``rtol`` is the integrator's,
    with an absolute tolerance of the same size (every state is O(1) or O(phi));
    below DOP853's floor, the absolute one only (``tolerances``).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    fx, fy = float(q[1]), float(q[2])
    Y1 = _end_state(phi, [float(q[0])], free, theta_end)
    rt, at = tolerances(rtol)
    if method == "closed" and not dense:
        got = pendulum.shot(Y1[:2], 0 if free == "theta" else 1, fx, fy, length)
        if got is not None:
            return Shot(y0=got[0], dy0=got[1], nfev=0, method="closed")
    if method == "verify" and not dense and dop853 is not None:
        Y0, nfev = dop853.integrate(lambda s, Y: _rhs_lean(Y, fx, fy), length, 0.0, Y1[:4],
                                    rt, at)
        return Shot(y0=Y0, dy0=np.full((4, 3), np.nan), nfev=nfev, method="verify")
    if not dense and dop853 is not None:
        # the lean DOP853 (same method and numbers as solve_ivp's, ~4x less overhead)
        Y0, nfev = dop853.integrate(lambda s, Y: _rhs_var_lean(Y, fx, fy), length, 0.0, Y1,
                                    rt, at)
        return Shot(y0=Y0[:4].copy(), dy0=Y0[4:].reshape(4, 3).copy(), nfev=nfev)
    sol = solve_ivp(_rhs_var, (length, 0.0), Y1, method=_METHOD, rtol=rt, atol=at,
                    args=(fx, fy), dense_output=dense)
    if sol.status != 0:
        raise FloatingPointError(f"shooting integration failed: {sol.message}")
    Y0 = sol.y[:, -1]
    return Shot(y0=Y0[:4].copy(), dy0=Y0[4:].reshape(4, 3).copy(), nfev=sol.nfev,
                sol=sol.sol if dense else None, method="integrate")


def verify_batch(phi: float, requests, rtol: float) -> np.ndarray:
    """The "verify" shots of many segments in one DOP853 integration: their states
    at the load point, shape (len(requests), 4), each to rtol as if shot alone
    (``dop853.integrate`` with lanes: common steps, every lane's own error norm).

    A request is (q, length, free, theta_end), as ``shoot`` takes them. Each lane
    runs in sigma = s / length from 1 to 0, so that lanes of different lengths
    share the steps. One vectorised loop replaces a Python loop per shot: the
    re-check of a whole run costs about one shot's overhead.
    """
    n = len(requests)
    Y1 = np.array([_end_state(phi, [float(q[0])], free, te)[:4]
                   for q, _, free, te in requests])
    fx = np.array([float(r[0][1]) for r in requests])
    fy = np.array([float(r[0][2]) for r in requests])
    ln = np.array([float(r[1]) for r in requests])

    def f(sig, Y):          # lane-major state; rhs takes (4, m) states column-wise
        return (ln * rhs(sig, Y.reshape(n, 4).T, fx, fy)).T.ravel()

    Y0, _ = dop853.integrate(f, 1.0, 0.0, Y1.ravel(), *tolerances(rtol), lanes=n)
    return Y0.reshape(n, 4)


def rolled_tail(phi: float, length: float, n: int):
    """The force-free tail of an end rolling on the substrate, beyond the contact:
    arrays sigma (0 excluded), theta, x, z from the contact, where theta = pi; a
    stress-free arc of curvature phi that curls up (z >= 0)."""
    sig = np.linspace(0.0, length, max(3, int(n * length) + 2))[1:]
    return sig, np.pi + phi * sig, -np.sin(phi * sig) / phi, (1.0 - np.cos(phi * sig)) / phi


def lying_tail(phi: float, length: float, n: int):
    """The rod lying flat on the substrate beyond a lying contact (a pressed hinge's
    neighbour), as ``rolled_tail``: theta = pi, straight, z = 0."""
    sig = np.linspace(0.0, length, max(3, int(n * length) + 2))[1:]
    return sig, np.full_like(sig, np.pi), -sig, np.zeros_like(sig)


def shape(phi: float, q, rtol: float = 1e-10, n: int = 201, length: float = 1.0,
          free: str = "theta", theta_end: float = 0.0, method: str = "closed"):
    """Shape of a segment from the load point (s = 0) to its end (s = length):
    arrays s, theta, kappa, x, z, with x and z measured from the end."""
    if method not in METHODS[:2]:
        raise ValueError(f"method must be one of {METHODS[:2]}, got {method!r}")
    fx, fy = float(q[1]), float(q[2])
    Y1 = _end_state(phi, [float(q[0])], free, theta_end)[:4]
    s = np.linspace(length, 0.0, n)
    if method == "closed":
        th, ka, x, z, ok = pendulum.flow(Y1[0], Y1[1], fx, fy, s[::-1] - length)
        if np.all(ok):
            return s[::-1].copy(), th, ka, x, z
    if length == 0.0:
        # a segment of no length (a rolled tail at the moment its contact is at the
        # tip): its end state, n times. solve_ivp over an empty span returns no array
        return s.copy(), *(np.full(n, float(v)) for v in Y1)
    sol = solve_ivp(rhs, (length, 0.0), Y1, method=_METHOD, rtol=rtol,
                    atol=rtol, args=(fx, fy), t_eval=s)
    if sol.status != 0:
        raise FloatingPointError(f"shape integration failed: {sol.message}")
    y = sol.y[:, ::-1]
    return sol.t[::-1], y[0], y[1], y[2], y[3]
