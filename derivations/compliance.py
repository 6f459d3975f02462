"""Derive the arch's linear compliance matrix C(Phi) with sympy, prove its
limits, and generate ``elastica_bvp/_compliance.py``.

The derivation follows Sec. III of Yoshida & Wada (2024), in units L = B = 1.

1. First integral of the elastica ``theta'' = f_x sin(theta) + f_y cos(theta)``
   with the moment-free end ``theta'(1) = Phi``::

       ds = dtheta / Phi * [1 + (2/Phi^2) f.(cos t_L - cos t, sin t - sin t_L)]^(-1/2)

2. Linearised in f/Phi^2: ``ds = dtheta/Phi * (1 - g(theta)/Phi^2)`` with
   ``g = f_x (cos t_L - cos t) + f_y (sin t - sin t_L)``.
3. Inextensibility, ``int ds = 1``, fixes the end angle ``t_L = Phi + delta``
   to first order: ``delta = int_0^Phi g dtheta / Phi^2``.
4. The geometric constraints (paper Eqs. 1-2) give
   ``dx = int cos(t) ds - sin(Phi)/Phi`` and
   ``dy = (1 - cos Phi)/Phi - int sin(t) ds``, both linear in f:
   ``(dx, dy) = C (f_x, f_y)``.

The closed forms lose every digit for small Phi (det C ~ Phi^2/960 is the
difference of terms of size 1/Phi^6), so the generated module evaluates a
Taylor series, also derived here, below ``SWITCH`` rad.

Run ``python derivations/compliance.py`` to verify the limits and rewrite
the generated module; ``--check`` only verifies and compares.
"""
from __future__ import annotations

import argparse
import pathlib
import sys
from functools import lru_cache

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

Phi = sp.symbols("Phi", positive=True)
theta = sp.symbols("theta", real=True)
f_x, f_y, k, mu = sp.symbols("f_x f_y k mu", real=True)

TARGET = pathlib.Path(__file__).resolve().parents[1] / "elastica_bvp" / "_compliance.py"

# Above this angle the closed forms are evaluated directly, below it the
# series. At 1.5 rad the closed form of det C cancels only ~350-fold
# (about 1e-13 relative) while the series needs < 30 terms.
SWITCH = 1.5
# Truncate each series where the next term is below this fraction of the
# value at SWITCH: far under double precision, so truncation never shows.
SERIES_RTOL = 1e-19

# The paper's printed formulas (Eqs. 14-17), to compare the derivation with.
PAPER = {
    "C_xx": 1 / (2 * Phi**2)
    - sp.cos(Phi) / Phi**3 * (sp.Rational(3, 2) * sp.sin(Phi) - Phi * sp.cos(Phi)),
    "C_xy": 1 / (2 * Phi**3)
    + sp.cos(Phi) / Phi**3 * (1 - sp.Rational(3, 2) * sp.cos(Phi) - Phi * sp.sin(Phi)),
    "C_yy": 1 / (2 * Phi**2)
    + sp.sin(Phi) / Phi**3 * (-2 + sp.Rational(3, 2) * sp.cos(Phi) + Phi * sp.sin(Phi)),
}


@lru_cache(maxsize=None)
def derive() -> dict[str, sp.Expr]:
    """Compliance entries and det C derived from the first integral."""
    # Step 1 -> 2: linearise the exact first integral in the force.
    eps = sp.symbols("epsilon")
    tL = sp.symbols("theta_L")
    exact = (1 + 2 * eps / Phi**2 * (f_x * (sp.cos(tL) - sp.cos(theta))
                                     + f_y * (sp.sin(theta) - sp.sin(tL)))) ** sp.Rational(-1, 2)
    lin = sp.series(exact, eps, 0, 2).removeO().subs(eps, 1)
    g = sp.expand(-(lin - 1) * Phi**2)       # ds = dtheta/Phi * (1 - g/Phi^2)
    g0 = g.subs(tL, Phi)                       # first order: evaluate at t_L = Phi
    # Step 3: inextensibility fixes the end-angle increment delta.
    delta = sp.integrate(g0, (theta, 0, Phi)) / Phi**2
    # Step 4: the two geometric constraints, linear in (f, delta).
    dx = sp.cos(Phi) * delta / Phi - sp.integrate(sp.cos(theta) * g0, (theta, 0, Phi)) / Phi**3
    dy = -(sp.sin(Phi) * delta / Phi - sp.integrate(sp.sin(theta) * g0, (theta, 0, Phi)) / Phi**3)
    C = sp.Matrix([[sp.diff(dx, f_x), sp.diff(dx, f_y)],
                   [sp.diff(dy, f_x), sp.diff(dy, f_y)]]).applyfunc(sp.simplify)
    # Linearity check: nothing of (dx, dy) is left once C f is removed.
    assert sp.simplify(dx - C[0, 0] * f_x - C[0, 1] * f_y) == 0
    assert sp.simplify(dy - C[1, 0] * f_x - C[1, 1] * f_y) == 0
    det = sp.simplify(sp.trigsimp(sp.expand_trig(C.det())))
    return {"C_xx": C[0, 0], "C_xy": C[0, 1], "C_yx": C[1, 0], "C_yy": C[1, 1], "det": det}


def stiffness_expressions() -> dict[str, sp.Expr]:
    """The paper's stiffnesses written through C (Eqs. 19-23)."""
    d = derive()
    C = sp.Matrix([[d["C_xx"], d["C_xy"]], [d["C_xy"], d["C_yy"]]])
    Ci = C.inv()
    K_pin = 2 * Ci[1, 1]
    K_el = K_pin * (k + 1 / C[0, 0]) / (k + Ci[0, 0])
    K_plus = K_pin / C[0, 0] / (Ci[0, 0] + mu * Ci[0, 1])
    K_minus = K_pin / C[0, 0] / (Ci[0, 0] - mu * Ci[0, 1])
    return {"K_pin": K_pin, "K_el": K_el, "K_plus": K_plus, "K_minus": K_minus, "Ci": Ci}


def verify() -> dict[str, sp.Expr]:
    """Prove the paper's statements symbolically; raise AssertionError if one fails.

    Returns the proven values so that callers can print them.
    """
    d = derive()
    s = stiffness_expressions()
    proven = {}
    # C is symmetric and equals the printed formulas.
    assert sp.simplify(d["C_xy"] - d["C_yx"]) == 0, "C is not symmetric"
    for name, printed in PAPER.items():
        assert sp.simplify(d[name] - printed) == 0, f"{name} differs from the paper"
    # mu_c = -C_xy(pi)/C_xx(pi) = 4/(3 pi).
    mu_c = sp.nsimplify(sp.simplify((-d["C_xy"] / d["C_xx"]).subs(Phi, sp.pi)), [sp.pi])
    assert sp.simplify(mu_c - 4 / (3 * sp.pi)) == 0, mu_c
    proven["mu_c"] = mu_c
    # lim_{Phi->0} K_el(Phi, 0) / K_el(Phi, oo) = 3/128.
    K0 = sp.simplify(s["K_el"].subs(k, 0))
    Kinf = sp.limit(s["K_el"], k, sp.oo)
    assert sp.simplify(Kinf - s["K_pin"]) == 0, "K_el(k->oo) is not K_pin"
    ratio = sp.limit(sp.simplify(K0 / s["K_pin"]), Phi, 0)
    assert ratio == sp.Rational(3, 128), ratio
    proven["K_el(0)/K_pin at Phi->0"] = ratio
    # C_xy/C_xx = 25/(16 Phi) + O(Phi).
    r = sp.series(d["C_xy"] / d["C_xx"], Phi, 0, 1).removeO()
    assert sp.simplify(r - sp.Rational(25, 16) / Phi) == 0, r
    proven["C_xy/C_xx at Phi->0"] = r
    # K_+(mu=0) = K_-(mu=0) = K_el(k=0).
    for name in ("K_plus", "K_minus"):
        assert sp.simplify(s[name].subs(mu, 0) - K0) == 0, name
    proven["K_el(k=0)"] = K0
    # The forms the numeric module uses, checked against the paper's ones.
    assert sp.simplify(s["K_pin"] - 2 * d["C_xx"] / d["det"]) == 0
    assert sp.simplify(s["K_el"] - 2 * (1 + k * d["C_xx"]) / (d["C_yy"] + k * d["det"])) == 0
    assert sp.simplify(s["K_plus"] - 2 / (d["C_yy"] - mu * d["C_xy"])) == 0
    assert sp.simplify(s["K_minus"] - 2 / (d["C_yy"] + mu * d["C_xy"])) == 0
    dxdy = -s["Ci"][0, 1] / (k + s["Ci"][0, 0])
    assert sp.simplify(dxdy - d["C_xy"] / (d["C_yy"] + k * d["det"])) == 0
    return proven


def series_coefficients(expr: sp.Expr) -> tuple[int, list[sp.Rational]]:
    """Write ``expr = Phi**p * sum_n a_n Phi**(2n)``; return p and a_n.

    The numerators are entire in Phi, so their Taylor series divided by the
    monomial denominator is the Laurent-free series of ``expr``.
    """
    num, den = sp.fraction(sp.together(expr))
    den_c, den_p = sp.Poly(den, Phi).terms()[0][1], sp.Poly(den, Phi).degree()
    assert sp.expand(den - den_c * Phi**den_p) == 0, den
    order = 16
    while True:
        poly = sp.Poly(sp.series(num, Phi, 0, den_p + order).removeO(), Phi)
        coeffs = {m[0] - den_p: c / den_c for m, c in poly.terms()}
        assert all(p >= 0 for p, c in coeffs.items() if c != 0), "series is not regular at 0"
        p0 = min(p for p, c in coeffs.items() if c != 0)
        assert all((p - p0) % 2 == 0 for p, c in coeffs.items() if c != 0), "not even/odd"
        a = [coeffs.get(p0 + 2 * n, sp.Integer(0)) for n in range((order - p0) // 2)]
        value = sum(abs(float(c)) * SWITCH ** (2 * n) for n, c in enumerate(a))
        if abs(float(a[-1])) * SWITCH ** (2 * (len(a) - 1)) < SERIES_RTOL * value:
            return p0, a
        order += 16


def _render() -> str:
    d = derive()
    printer = NumPyPrinter({"fully_qualified_modules": False})
    out = [
        '"""Compliance matrix of the arch: GENERATED by derivations/compliance.py, do not edit.',
        "",
        "Closed forms (derived with sympy from the elastica's first integral) for",
        "Phi >= SWITCH, Taylor series below it, where the closed forms cancel.",
        '"""',
        "import numpy as np",
        "from numpy import cos, sin",
        "",
        f"SWITCH = {SWITCH!r}  # rad",
        "",
    ]
    for name in ("C_xx", "C_xy", "C_yy", "det"):
        p, a = series_coefficients(d[name])
        closed = printer.doprint(d[name]).replace("numpy.", "")
        out += [
            f"# {name} = Phi**{p} * sum_n a_n Phi**(2n), exact rationals from sympy",
            f"_{name}_P = {p}",
            f"_{name}_A = (",
            *[f"    {float(c)!r},  # {c}" for c in a],
            ")",
            "",
            "",
            f"def {name}(Phi):",
            f'    """{name}(Phi) for Phi in (0, pi], vectorised; no input checks."""',
            "    Phi = np.asarray(Phi, dtype=float)",
            "    small = Phi < SWITCH",
            "    x = np.where(small, Phi, 0.0) ** 2",
            f"    acc = np.full_like(x, _{name}_A[-1])",
            f"    for a in _{name}_A[-2::-1]:",
            "        acc = acc * x + a",
            "    with np.errstate(divide='ignore', invalid='ignore'):",
            f"        closed = {closed}",
            f"    return np.where(small, acc * np.where(small, Phi, 0.0) ** _{name}_P, closed)",
            "",
            "",
        ]
    return "\n".join(out).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="verify and compare with the committed module; write nothing")
    args = ap.parse_args(argv)
    proven = verify()
    for key, val in proven.items():
        print(f"proven: {key} = {val}")
    text = _render()
    if args.check:
        same = TARGET.exists() and TARGET.read_text() == text
        print(f"{TARGET.name}: {'up to date' if same else 'DIFFERS from a fresh generation'}")
        return 0 if same else 1
    TARGET.write_text(text)
    print(f"wrote {TARGET}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
