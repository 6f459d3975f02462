"""The elastica in closed form: Kirchhoff's kinetic analogue, solved by Jacobi functions.

Between the load point and an end the internal force is constant, and the
elastica of ode.py, ``theta'' = f_x sin(theta) + f_y cos(theta)``, is a pendulum:
with ``F = |f|``, ``beta = atan2(f_y, f_x)`` and ``phi = theta + beta - pi``,

    phi'' = -F sin(phi),      w^2 = kappa^2 / 4 + F sin^2(phi / 2)   (conserved).

``w^2 < F`` librates, ``w^2 > F`` rotates; both are Jacobi elliptic functions
of a linear argument, so a shot costs a handful of special-function calls
whatever the tolerance (DOP853's step count grows as tol^(-1/8)).

The positions need ``int cos(phi)`` and ``int sin(phi)``. Textbook forms
divide differences of O(1) numbers by F, which loses log10(1/F) digits on the
nearly circular arcs of small loads. Here they are written without that
cancellation: ``int sin^2(am) du`` is Carlson's R_D (the integral D(a|m)), and
the sine integral is a product of sines, so the formulas hold uniformly down
to F = 0 (a circle).

Near the separatrix ``w^2 = F`` (the pendulum's homoclinic orbit, K ->
infinity) scipy's functions, which take m, lose the digits of 1 - m to its
rounding, and D(a|m) is stiff in the amplitude a where the rod lingers by the
saddle (a rod lying along a compressive force: a pressed hinge's neighbour, a
strut at large loads). There ``flow`` takes the parameter's complement m1 from
the state without cancellation, the Jacobi functions and Jacobi's epsilon
E(u) from the descending Landen sequence started at k' = sqrt(m1)
(``_landen``), and ``int cos(phi)`` from E(u), which is smooth in u. Only
m1 below M1_MIN (the saddle itself, to rounding) is left to the integrator:
``valid`` says so.

Derivatives for Newton come from a fourth-order central difference, evaluated
in the same vectorised call as the point itself (13 lanes).
"""
from __future__ import annotations

import numpy as np
from scipy import special

# Within this relative distance of the separatrix the elliptic parameter m is
# within SEPARATRIX of 1, where scipy's K(m), sn(u|m) and R_D lose the digits
# of 1 - m (1e-7 in sn at 1 - m = 1e-8): a call with such a lane is computed
# from m1 = 1 - m itself (``_near_separatrix``). Below M1_MIN the Landen
# sequence's N_LANDEN steps do not converge (k' = 1e-12 needs 9): the integrator.
SEPARATRIX = 1e-6
M1_MIN = 1e-24
N_LANDEN = 10
MIN_RATE = 1e-2
_M_MAX = 1.0 - 0.5 * SEPARATRIX    # keeps K(m) finite on refused lanes


def _dD(a, a0, m):
    """D(a|m) - D(a0|m), D(a|m) = int_0^a sin^2 t / sqrt(1 - m sin^2 t) dt, any real a, m < 1."""
    full = special.elliprd(0.0, 1.0 - m, 1.0) / 3.0      # D(pi/2 | m)
    out = 0.0
    for x, sign in ((a, 1.0), (a0, -1.0)):
        n = np.round(x / np.pi)
        xr = x - n * np.pi
        sx = np.sin(xr)
        out = out + sign * (sx ** 3 / 3.0 * special.elliprd(np.cos(xr) ** 2, 1.0 - m * sx * sx, 1.0)
                            + 2.0 * n * full)
    return out


def _librate(h0, sh, kappa0, F, w, t):
    """sin(phi/2) = k sn(u|m), kappa = 2 w cn(u|m), u = sqrt(F) t + u0, m = k^2 = w^2/F."""
    m = np.minimum(w * w / F, _M_MAX)
    sF = np.sqrt(F)
    k = np.sqrt(m)
    a0 = np.arctan2(sh, 0.5 * kappa0 / sF)
    sn, cn, dn, a = special.ellipj(special.ellipkinc(a0, m) + sF * t, m)
    sa0 = np.sin(a0)
    dn0 = np.sqrt(1.0 - m * sa0 * sa0)
    dphi = 2.0 * (np.arctan2(k * sn, dn) - np.arctan2(k * sa0, dn0))
    Is = 4.0 * w / F * np.sin(0.5 * (a + a0)) * np.sin(0.5 * (a - a0))
    Ic = t - 2.0 * m / sF * _dD(a, a0, m)
    return dphi, 2.0 * w * cn, Is, Ic


def _rotate(h0, sh, kappa0, F, w, t):
    """phi/2 = am(v|m), kappa = 2 sigma w dn(v|m), v = sigma w t + v0, m = 1/k^2 = F/w^2."""
    m = np.minimum(F / (w * w), _M_MAX)
    rate = np.where(kappa0 < 0, -w, w)
    sn, cn, dn, a = special.ellipj(special.ellipkinc(h0, m) + rate * t, m)
    dn0 = np.sqrt(1.0 - m * sh * sh)
    Is = 2.0 * np.sin(a - h0) * np.sin(a + h0) / (rate * (dn + dn0))
    Ic = t - 2.0 / rate * _dD(a, h0, m)
    return 2.0 * (a - h0), 2.0 * rate * dn, Is, Ic


def _landen(u, m1):
    """sn, cn, dn, am and Jacobi's epsilon E(u) = int_0^u dn^2 at m = 1 - m1, with
    m1 given (not 1 - m: near m = 1 its digits are m1's): the descending Landen
    (AGM) sequence from a = 1, b = k' = sqrt(m1), c = k, as scipy's ellipj runs
    it, with Jacobi's zeta Z(u) = sum c_n sin(phi_n) and E/K = 1 - sum 2^(n-1)
    c_n^2 (Abramowitz & Stegun 16.4, 17.6) from the same sequence; E(u) = Z(u) +
    (E/K) u. dn = sqrt(cn^2 + m1 sn^2) keeps its relative accuracy where cn is
    small. At most N_LANDEN steps, ending once every c_n is below 1e-17 a_n (a
    further step would only double phi_N and halve it back)."""
    a, b, c = np.ones_like(u), np.sqrt(m1), np.sqrt(1.0 - m1)
    steps = []
    sum_c2 = c * c                      # c_0^2 + 2 c_1^2 + 4 c_2^2 + ...
    two = 1.0
    for _ in range(N_LANDEN):
        a, b, c = 0.5 * (a + b), np.sqrt(a * b), 0.5 * (a - b)
        two *= 2.0
        sum_c2 = sum_c2 + two * c * c
        steps.append((a, c))
        if np.all(c <= 1e-17 * a):
            break
    phi = two * a * u
    zeta = np.zeros_like(u)
    for a, c in reversed(steps):
        zeta = zeta + c * np.sin(phi)
        phi = 0.5 * (phi + np.arcsin(c * np.sin(phi) / a))
    sn, cn = np.sin(phi), np.cos(phi)
    return sn, cn, np.sqrt(cn * cn + m1 * sn * sn), phi, zeta + (1.0 - 0.5 * sum_c2) * u


def _F(phi, m1):
    """The incomplete elliptic integral F(phi | 1 - m1), any real phi (Carlson R_F,
    with 1 - m sin^2 written as cos^2 + m1 sin^2)."""
    n = np.round(phi / np.pi)
    r = phi - n * np.pi
    s, c = np.sin(r), np.cos(r)
    return (2.0 * n * special.elliprf(0.0, m1, 1.0)
            + s * special.elliprf(c * c, c * c + m1 * s * s, 1.0))


def _landen_from(u0, du, m1):
    """``_landen`` at u0 and at u0 + du, in one vectorised call."""
    n = len(u0)
    out = _landen(np.concatenate([u0, u0 + du]), np.concatenate([m1, m1]))
    return [o[:n] for o in out], [o[n:] for o in out]


def _librate_near(h0, sh, kappa0, F, w, t, m1):
    """``_librate`` from m1: int cos(phi) dt = -t + 2 (E(u) - E(u0)) / sqrt(F)."""
    sF = np.sqrt(F)
    k = np.sqrt(1.0 - m1)
    a0 = np.arctan2(sh, 0.5 * kappa0 / sF)
    # (a0 again from the sequence itself, as a is: their difference is consistent)
    (sn0, _, dn0, a0, E0), (sn, cn, dn, a, E) = _landen_from(_F(a0, m1), sF * t, m1)
    dphi = 2.0 * (np.arctan2(k * sn, dn) - np.arctan2(k * sn0, dn0))
    Is = 4.0 * w / F * np.sin(0.5 * (a + a0)) * np.sin(0.5 * (a - a0))
    return dphi, 2.0 * w * cn, Is, -t + 2.0 * (E - E0) / sF


def _rotate_near(h0, sh, kappa0, F, w, t, m1):
    """``_rotate`` from m1: int cos(phi) dt = t - 2 (rate t - (E(v) - E(v0))) / (m rate)."""
    rate = np.where(kappa0 < 0, -w, w)
    (_, _, dn0, h0, E0), (sn, cn, dn, a, E) = _landen_from(_F(h0, m1), rate * t, m1)
    Is = 2.0 * np.sin(a - h0) * np.sin(a + h0) / (rate * (dn + dn0))
    Ic = t - 2.0 * (rate * t - (E - E0)) / ((1.0 - m1) * rate)
    return 2.0 * (a - h0), 2.0 * rate * dn, Is, Ic


def _near_separatrix(h0, sh, kappa0, F, w, t):
    """flow's four outputs and m1 on every lane, each in its own regime, with
    m1 = 1 - m from F - w^2 = F cos^2(phi/2) - kappa^2/4 (no cancellation)."""
    gap = F * np.cos(h0) ** 2 - 0.25 * kappa0 ** 2
    args = np.broadcast_arrays(h0, sh, kappa0, F, w, t, gap)
    shape = args[0].shape
    args = [np.atleast_1d(x) for x in args]
    lib = args[-1] > 0
    m1 = np.where(lib, args[-1] / args[3], -args[-1] / args[4] ** 2)
    out = _by_regime(lib, _librate_near, _rotate_near, args[:-1] + [np.maximum(m1, M1_MIN)])
    return [o.reshape(shape) for o in out], m1.reshape(shape)


def _by_regime(lib, librate, rotate, args):
    """flow's four outputs, each lane by its own regime's formulas (``lib``: the
    librating lanes; ``args`` broadcast to its shape)."""
    out = [np.empty(lib.shape) for _ in range(4)]
    for mask, fn in ((lib, librate), (~lib, rotate)):
        if mask.any():
            for o, v in zip(out, fn(*(x[mask] for x in args))):
                o[mask] = v
    return out


def flow(theta0, kappa0, fx, fy, t):
    """State after an arc length t (either sign) from (theta0, kappa0).

    Arguments broadcast against each other. Returns ``theta, kappa, dx, dz,
    valid`` with ``dx = int cos(theta)``, ``dz = -int sin(theta)`` over the
    arc (the conventions of ode.py) and ``valid`` False where the closed form
    does not vouch for itself (see SEPARATRIX, MIN_RATE).

    Examples
    --------
    Unloaded, the rod is a circle of curvature kappa0: dx = sin(kappa0 t) / kappa0.

    >>> th, ka, dx, dz, ok = flow(0.0, 2.0, 0.0, 0.0, 1.0)
    >>> bool(ok), float(th), round(float(dx), 12)
    (True, 2.0, 0.454648713413)
    """
    theta0, kappa0, fx, fy, t = (np.asarray(v, dtype=float) for v in (theta0, kappa0, fx, fy, t))
    F = np.hypot(fx, fy)
    beta = np.arctan2(fy, fx)
    h0 = 0.5 * (theta0 + beta - np.pi)
    h0 = h0 - np.pi * np.round(h0 / np.pi)               # phi0 / 2 in [-pi/2, pi/2]
    sh = np.sin(h0)
    w2 = 0.25 * kappa0 ** 2 + F * sh * sh
    w = np.sqrt(w2)
    lib = w2 < F
    near = (np.abs(w2 - F) <= SEPARATRIX * F) & (F > 0)
    # w = 0 (a straight, unloaded rod) divides by zero: valid says so below
    with np.errstate(divide="ignore", invalid="ignore"):
        # one regime for all lanes is the rule; a mix is split (the separatrix's neighbourhood)
        clear = True         # off the saddle: the closed form vouches for itself
        if near.any():
            (dphi, kappa, Is, Ic), m1 = _near_separatrix(h0, sh, kappa0, F, w, t)
            clear = m1 > M1_MIN
        elif lib.all():
            dphi, kappa, Is, Ic = _librate(h0, sh, kappa0, F, w, t)
        elif not lib.any():
            dphi, kappa, Is, Ic = _rotate(h0, sh, kappa0, F, w, t)
        else:
            args = np.broadcast_arrays(h0, sh, kappa0, F, w, t)
            dphi, kappa, Is, Ic = _by_regime(np.broadcast_to(lib, args[0].shape),
                                             _librate, _rotate, args)
    cb, sb = np.cos(beta), np.sin(beta)
    # theta = phi + pi - beta: cos(theta) = -cos(phi - beta), sin(theta) = -sin(phi - beta)
    dx = -(cb * Ic + sb * Is)
    dz = cb * Is - sb * Ic
    # a nearly straight, nearly unloaded rod (w -> 0) divides by the rate w: the
    # integrator is exact there anyway (arches have |kappa| ~ phi where F is small)
    valid = (clear & (w > MIN_RATE) & np.isfinite(dphi) & np.isfinite(dx)
             & np.isfinite(dz))
    return theta0 + dphi, kappa, dx, dz, valid


# Derivatives: a sixth-order central difference with steps FD_STEP (angles,
# curvatures) and FD_STEP * sqrt(F) (forces: the shape's phase is sqrt(F) s).
# It balances truncation, ~h^6, against rounding, ~1e-14 / h: over random
# shots its error is ~1e-12 typically and below 5e-11 away from the separatrix
# (tests/test_pendulum.py). The fourth-order quotient from the same lanes
# estimates the truncation; where the two differ by more than JAC_TOL (near
# the separatrix, or where a large force amplifies rounding) the shot is
# refused and the integrator does it with its variational equations.
FD_STEP = 1e-3
JAC_TOL = 1e-9
_STENCIL = np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0])
_W6 = np.array([-1.0, 9.0, -45.0, 45.0, -9.0, 1.0]) / 60.0
_W4 = np.array([0.0, 1.0, -8.0, 8.0, -1.0, 0.0]) / 12.0
FD_SHRINK, FD_TRIES = 0.125, 5    # retries with smaller steps (see ``shot``)
_LANES = 1 + 3 * len(_STENCIL)
# lane i > 0 steps unknown (i - 1) // 6 by _STENCIL[(i - 1) % 6]
_OFFSETS = np.zeros((_LANES, 3))
for _j in range(3):
    _OFFSETS[1 + 6 * _j:7 + 6 * _j, _j] = _STENCIL


def shot(y_end, free_index: int, fx: float, fy: float, length: float):
    """Closed-form shot from the end (s = length) back to s = 0.

    ``y_end = (theta, kappa)`` at the end; ``free_index`` (0: theta, 1: kappa)
    says which of them is the unknown q0. Returns ``(y0, dy0)`` as ode.Shot
    holds them (the state at s = 0 relative to the end, and its derivative in
    (q0, f_x, f_y), shape (4, 3)), or None when the closed form cannot vouch
    for them (a lane on the separatrix, or derivatives not within JAC_TOL).

    Where the two difference quotients disagree, the steps shrink (FD_SHRINK,
    up to FD_TRIES times) before the shot is refused. At large forces the map
    varies on a scale ~1/amplification of its inputs, finer than FD_STEP: a
    166 deg arch's long segment at |f| = 46 gives 4e-3 between the quotients at
    the default step, and the integrator took 85 % of such a run's time.
    Smaller steps bring the quotients together, while rounding, ~1e-16 |y0| / h,
    stays below JAC_TOL relative to the large derivatives there.
    """
    sf = max(1.0, (fx * fx + fy * fy) ** 0.25)
    h = np.array([FD_STEP, FD_STEP * sf, FD_STEP * sf])
    centre = np.array([y_end[free_index], fx, fy])
    jac = np.zeros((4, 3))             # the accepted columns
    todo = np.ones(3, dtype=bool)       # the columns whose quotients still disagree
    y0 = None
    for _ in range(FD_TRIES):
        lanes = centre + _OFFSETS * h
        if free_index == 0:
            th, ka = lanes[:, 0], float(y_end[1])
        else:
            th, ka = float(y_end[0]), lanes[:, 0]
        T, K, X, Z, ok = flow(th, ka, lanes[:, 1], lanes[:, 2], -length)
        if not ok.all():
            return None
        Y = np.vstack([T, K, X, Z])                    # (4, lanes)
        y0 = Y[:, 0].copy() if y0 is None else y0
        blocks = Y[:, 1:].reshape(4, 3, len(_STENCIL))
        d6 = blocks @ _W6 / h
        d4 = blocks @ _W4 / h
        # each column to JAC_TOL relative to the largest derivative, as one test
        # of the whole Jacobian would hold it; a column that agrees keeps its step
        size = 1.0 + np.max(np.abs(np.where(todo, d6, jac)))
        good = todo & (np.max(np.abs(d6 - d4), axis=0) <= JAC_TOL * size)
        jac[:, good] = d6[:, good]
        todo &= ~good
        if not todo.any():
            return y0, jac
        h = np.where(todo, h * FD_SHRINK, h)
    return None
