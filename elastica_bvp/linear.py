"""Linear theory of the indented arch (Yoshida & Wada 2024, Sec. III).

Dimensionless units throughout: half length L = 1, bending modulus B = 1, so
forces are ``F L^2 / B`` and displacements ``Delta / L``. Angles are in
radians here (the CLI takes degrees).

Small indentations obey ``(dx, dy) = C(phi) @ (f_x, f_y)``, where ``(f_x, f_y)``
is the substrate's force on the right end (``f_x > 0`` outward) and ``dx`` the
outward displacement of that end. ``P = 2 f_y``. Every stiffness below is
written in a form without needless cancellation, proven equal to the paper's
form in ``derivations/compliance.py``:

====================  ======================================  =====================
quantity              here                                    paper
====================  ======================================  =====================
``K_pin``             ``2 C_xx / det C``                      ``2 (C^-1)_yy``
``K_el(k)``           ``2 (1 + k C_xx) / (C_yy + k det C)``   Eq. (20)
``K_plus(mu)``        ``2 / (C_yy - mu C_xy)``                ``K_+``, Eq. (23)
``K_minus(mu)``       ``2 / (C_yy + mu C_xy)``                ``K_-``
``dx_over_dy(k)``     ``C_xy / (C_yy + k det C)``             Eq. (22)
====================  ======================================  =====================

Examples
--------
>>> import numpy as np
>>> from elastica_bvp import linear
>>> round(float(linear.mu_unfold_pin(np.radians(110))), 3)
0.36
>>> round(float(np.degrees(linear.phi_c())), 2)
141.55
>>> linear.phase(np.radians(110), 0.4)
'pinning'
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from . import _compliance as _c

#: The critical friction coefficient above which no arch folds, 4/(3 pi).
MU_C = 4.0 / (3.0 * np.pi)

PHASES = ("unfolding", "pinning", "folding")


def _check(name: str, value, lo: float, hi: float, lo_open: bool, hi_open: bool, unit: str = ""):
    """Return ``value`` as a float array, or raise ValueError naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    lo_ok = arr > lo if lo_open else arr >= lo
    hi_ok = arr < hi if hi_open else arr <= hi
    if not np.all(lo_ok & hi_ok):  # NaN fails both comparisons
        bad = arr[~(lo_ok & hi_ok)].flat[0]
        rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        raise ValueError(f"{name} must be in {rng}{unit}, got {bad!r}")
    return arr


def check_phi(phi):
    """Validate the half-opening angle (rad): 0 < phi <= pi."""
    return _check("phi", phi, 0.0, np.pi, True, False, " rad")


def check_mu(mu):
    """Validate a friction coefficient: 0 <= mu < inf."""
    return _check("mu", mu, 0.0, np.inf, False, True)


def check_k(k):
    """Validate a spring stiffness k L^3/B: 0 <= k <= inf (inf = pinned)."""
    return _check("k", k, 0.0, np.inf, False, False)


def C(phi):
    """Compliance matrix, shape ``phi.shape + (2, 2)``."""
    phi = check_phi(phi)
    xx, xy, yy = _c.C_xx(phi), _c.C_xy(phi), _c.C_yy(phi)
    return np.stack([np.stack([xx, xy], -1), np.stack([xy, yy], -1)], -2)


def C_inv(phi):
    """Rigidity matrix C^-1 through the adjugate and the cancellation-free det."""
    phi = check_phi(phi)
    xx, xy, yy, det = _c.C_xx(phi), _c.C_xy(phi), _c.C_yy(phi), _c.det(phi)
    return np.stack([np.stack([yy, -xy], -1), np.stack([-xy, xx], -1)], -2) / det[..., None, None]


def det_C(phi):
    """det C(phi), ~ phi^2/960 for small phi."""
    return _c.det(check_phi(phi))


def K_pin(phi):
    """Stiffness P/dy with both ends pinned, ``2 (C^-1)_yy``."""
    phi = check_phi(phi)
    return 2.0 * _c.C_xx(phi) / _c.det(phi)


def K_el(phi, k):
    """Stiffness with ends on horizontal springs ``f_x = -k dx``; k = inf is pinned."""
    phi, k = np.broadcast_arrays(check_phi(phi), check_k(k))
    xx, yy, det = _c.C_xx(phi), _c.C_yy(phi), _c.det(phi)
    finite = np.isfinite(k)
    kf = np.where(finite, k, 0.0)
    return np.where(finite, 2.0 * (1.0 + kf * xx) / (yy + kf * det), 2.0 * xx / det)


def K_plus(phi, mu):
    """Stiffness of an arch whose ends slip outward, f_x = -mu f_y (``K_+``)."""
    phi, mu = np.broadcast_arrays(check_phi(phi), np.asarray(mu, dtype=float))
    _check("mu", np.abs(mu), 0.0, np.inf, False, True)  # K_+(-mu) = K_-(mu) is allowed
    return 2.0 / (_c.C_yy(phi) - mu * _c.C_xy(phi))


def K_minus(phi, mu):
    """Stiffness of an arch whose ends slip inward, f_x = +mu f_y (``K_-``)."""
    return K_plus(phi, -np.asarray(mu, dtype=float))


def dx_over_dy(phi, k=0.0):
    """Outward end displacement per indentation with spring ends (0 for k = inf)."""
    phi, k = np.broadcast_arrays(check_phi(phi), check_k(k))
    finite = np.isfinite(k)
    kf = np.where(finite, k, 0.0)
    val = _c.C_xy(phi) / (_c.C_yy(phi) + kf * _c.det(phi))
    return np.where(finite, val, 0.0)


def fx_over_fy_pinned(phi):
    """Force ratio at pinned ends, ``-C_xy/C_xx`` (negative: the pin pulls inward)."""
    phi = check_phi(phi)
    return -_c.C_xy(phi) / _c.C_xx(phi)


def mu_unfold_pin(phi):
    """Unfolding-pinning boundary ``mu = C_xy/C_xx`` (meaningful where positive)."""
    return -fx_over_fy_pinned(phi)


def mu_fold_pin(phi):
    """Folding-pinning boundary ``mu = -C_xy/C_xx`` (meaningful where positive)."""
    return fx_over_fy_pinned(phi)


@lru_cache(maxsize=1)
def phi_c() -> float:
    """Root of (C^-1)_xy, i.e. of C_xy, in (pi/2, pi): the unfolding-folding angle at mu = 0.

    Bracketed root finding to 1e-15 rad; the closed form is smooth there.
    """
    return brentq(lambda p: float(_c.C_xy(p)), np.pi / 2, np.pi, xtol=1e-15, rtol=1e-15)


def phase(phi, mu):
    """'unfolding', 'pinning' or 'folding' at small indentation.

    An end sticks while ``|f_x| <= mu f_y``: on a boundary the arch is pinned.
    Returns a str for scalar input, else an array of str.
    """
    phi, mu = np.broadcast_arrays(check_phi(phi), check_mu(mu))
    r = -fx_over_fy_pinned(phi)  # C_xy/C_xx: > 0 wants to unfold, < 0 to fold
    out = np.where(mu < r, "unfolding", np.where(mu < -r, "folding", "pinning"))
    return str(out) if out.ndim == 0 else out


def summary(phi, mu=None, k=None) -> dict:
    """Everything the linear theory says about one arch, as plain floats.

    ``k`` (spring ends) is optional: ``K_spring`` is None without it and
    ``dx_over_dy`` is then the frictionless (k = 0) value.
    """
    phi = float(check_phi(phi))
    out = {
        "phi_deg": float(np.degrees(phi)),
        "mu": None if mu is None else float(check_mu(mu)),
        "k": None if k is None else float(check_k(k)),
        "C": C(phi).tolist(),
        "C_inv": C_inv(phi).tolist(),
        "det_C": float(det_C(phi)),
        "K_pin": float(K_pin(phi)),
        "K_unfold": None if mu is None else float(K_plus(phi, mu)),
        "K_fold": None if mu is None else float(K_minus(phi, mu)),
        "K_spring": None if k is None else float(K_el(phi, k)),
        "dx_over_dy": float(dx_over_dy(phi, 0.0 if k is None else k)),
        "fx_over_fy_pinned": float(fx_over_fy_pinned(phi)),
        "mu_unfold_pin": float(mu_unfold_pin(phi)),
        "mu_fold_pin": float(mu_fold_pin(phi)),
        "phase": None if mu is None else phase(phi, mu),
        "phi_c_deg": float(np.degrees(phi_c())),
        "mu_c": MU_C,
    }
    return out
