"""The sympy derivation proves the paper's statements and generated the module we import."""
import sympy as sp

import compliance as deriv


def test_symbolic_statements_hold():
    proven = deriv.verify()          # raises AssertionError on any failed identity
    assert proven["mu_c"] == 4 / (3 * sp.pi)
    assert proven["K_el(0)/K_pin at Phi->0"] == sp.Rational(3, 128)
    assert sp.simplify(proven["C_xy/C_xx at Phi->0"] - sp.Rational(25, 16) / deriv.Phi) == 0


def test_committed_module_is_a_fresh_generation():
    assert deriv.TARGET.read_text() == deriv._render(), (
        "elastica_bvp/_compliance.py differs from a fresh generation: "
        "run python derivations/compliance.py")


def test_series_coefficients_match_sympy_series():
    # an independent route to the coefficients: sympy's own series of the quotient
    d = deriv.derive()
    for name in ("C_xx", "C_xy", "C_yy", "det"):
        p, a = deriv.series_coefficients(d[name])
        ref = sp.series(d[name], deriv.Phi, 0, p + 8).removeO()
        mine = sum(c * deriv.Phi ** (p + 2 * n) for n, c in enumerate(a[:4]))
        assert sp.simplify(sp.expand(ref - mine)) == 0, name
