"""A lean DOP853 for small systems: scipy's algorithm, without its per-step overhead.

The shooting corrector integrates a 16-dimensional system (the elastica and its
variational equations) a few hundred times per run, with ~12 steps each. At that
size scipy's ``solve_ivp`` spends more time in its generic machinery (function
wrappers, step objects, status bookkeeping) than in the right-hand side. This is
the same method -- Dormand-Prince 8(5,3) with scipy's coefficients, its error
norm, its step-size controller and its initial step -- written as one loop, so
that it returns the same numbers to within the tolerance, about 4x faster.
No dense output (``solve_ivp`` keeps that job).
"""
from __future__ import annotations

import math

import numpy as np
# The coefficient tables are scipy's own (a private module, stable since scipy 1.4):
# the same numbers as solve_ivp(method="DOP853"), so the two agree step for step.
from scipy.integrate._ivp import dop853_coefficients as _dc

_NS = _dc.N_STAGES
_A = _dc.A[:_NS, :_NS]
_B = _dc.B
_C = _dc.C[:_NS]
_E3 = _dc.E3
_E5 = _dc.E5
# rows of A padded to all stages (zeros beyond s): one product per stage, no slicing
_ROWS = [np.concatenate([_A[s, :s], np.zeros(_NS + 1 - s)]) for s in range(_NS)]
_CS = [float(c) for c in _C]
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_EXPONENT = -1.0 / 8.0          # error estimator order 7, as in scipy


def _rms(x):
    return math.sqrt(float(np.dot(x, x)) / x.size)


def _initial_step(f, t0, y0, f0, direction, rtol, atol):
    """scipy's select_initial_step (Hairer, Norsett & Wanner, II.4)."""
    scale = atol + np.abs(y0) * rtol
    d0, d1 = _rms(y0 / scale), _rms(f0 / scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    f1 = f(t0 + h0 * direction, y0 + h0 * direction * f0)
    d2 = _rms((f1 - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100 * h0, h1)


def integrate(f, t0: float, t1: float, y0, rtol: float, atol: float, lanes: int = 1):
    """y(t1) of y' = f(t, y), y(t0) = y0; returns (y1, nfev).

    ``lanes > 1``: y holds that many independent systems of equal size, one after
    the other, integrated with common steps. The error norm is then each lane's
    own (scipy's norm over its components), and the step is accepted only when
    every lane's is: each lane meets rtol, atol as if integrated alone (with
    smaller steps than it alone would need).

    Raises FloatingPointError when the step size falls below the spacing of
    floating-point numbers, as solve_ivp fails.
    """
    y = np.array(y0, dtype=float)
    n = y.size
    if lanes < 1 or n % lanes:
        raise ValueError(f"lanes = {lanes} does not divide the state size {n}")
    m = n // lanes
    direction = 1.0 if t1 > t0 else -1.0
    t = float(t0)
    fy = f(t, y)
    nfev = 1
    h = _initial_step(f, t, y, fy, direction, rtol, atol)
    nfev += 1
    K = np.zeros((_NS + 1, n))     # zeros: the padded rows multiply unset stages by 0
    while (t - t1) * direction < 0:
        min_step = 10 * abs(np.nextafter(t, direction * np.inf) - t)
        h = max(min(h, abs(t1 - t)), min_step)
        rejected = False
        while True:
            if h < min_step:
                raise FloatingPointError("step size below the floating-point spacing")
            hs = h * direction
            t_new = t + hs
            if (t_new - t1) * direction > 0:
                t_new = t1
            hs = t_new - t
            K[0] = fy
            for s in range(1, _NS):
                K[s] = f(t + _CS[s] * hs, y + hs * (_ROWS[s] @ K))
            y_new = y + hs * (_B @ K[:_NS])
            f_new = f(t_new, y_new)
            K[_NS] = f_new
            nfev += _NS
            scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
            e5 = (_E5 @ K) / scale
            e3 = (_E3 @ K) / scale
            if lanes == 1:
                n5, n3 = float(e5 @ e5), float(e3 @ e3)
                if n5 == 0.0 and n3 == 0.0:
                    err = 0.0
                else:
                    err = abs(hs) * n5 / math.sqrt((n5 + 0.01 * n3) * n)
            else:
                n5 = np.einsum("ij,ij->i", e5.reshape(lanes, m), e5.reshape(lanes, m))
                n3 = np.einsum("ij,ij->i", e3.reshape(lanes, m), e3.reshape(lanes, m))
                den = np.sqrt((n5 + 0.01 * n3) * m)
                err = float(np.max(np.where(den > 0, abs(hs) * n5 / np.where(den > 0, den, 1.0),
                                            0.0)))
            if err < 1.0:
                factor = _MAX_FACTOR if err == 0 else min(_MAX_FACTOR,
                                                           _SAFETY * err ** _EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h = abs(hs) * factor
                break
            h = abs(hs) * max(_MIN_FACTOR, _SAFETY * err ** _EXPONENT)
            rejected = True
        t, y, fy = t_new, y_new, f_new
    return y, nfev
