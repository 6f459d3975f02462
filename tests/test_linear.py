"""Linear theory: exact to 1e-12 against 50-digit mpmath, the paper's numbers, bad input."""
import math

import mpmath as mp
import numpy as np
import pytest

from elastica_bvp import linear

mp.mp.dps = 50
RTOL = 1e-12   # the requirement


def ref_C(phi):
    P = mp.mpf(float(phi))
    s, c = mp.sin(P), mp.cos(P)
    xx = 1 / (2 * P**2) - c / P**3 * (mp.mpf(3) / 2 * s - P * c)
    xy = 1 / (2 * P**3) + c / P**3 * (1 - mp.mpf(3) / 2 * c - P * s)
    yy = 1 / (2 * P**2) + s / P**3 * (-2 + mp.mpf(3) / 2 * c + P * s)
    return xx, xy, yy


def grid():
    g = np.logspace(-6, np.log10(np.pi - 1e-6), 241)
    extra = [1e-6, 1e-4, 1e-2, 1.4999999999, 1.5, 1.5000000001, np.pi - 1e-3, np.pi - 1e-6, np.pi]
    return np.unique(np.concatenate([g, extra]))


def rel(a, b):
    return abs(float((mp.mpf(float(a)) - b) / b))


def test_precision_against_mpmath():
    phi_c = linear.phi_c()
    worst = {}
    for phi in grid():
        xx, xy, yy = ref_C(phi)
        det = xx * yy - xy**2
        K10 = 2 * (1 + 10 * xx) / (yy + 10 * det)
        vals = {
            "C_xx": (linear.C(phi)[0, 0], xx), "C_yy": (linear.C(phi)[1, 1], yy),
            "det": (linear.det_C(phi), det), "K_pin": (linear.K_pin(phi), 2 * xx / det),
            "C_inv_xx": (linear.C_inv(phi)[0, 0], yy / det),
            "K_el(0)": (linear.K_el(phi, 0.0), 2 / yy), "K_el(10)": (linear.K_el(phi, 10.0), K10),
            "K_plus(0.3)": (linear.K_plus(phi, 0.3), 2 / (yy - mp.mpf(0.3) * xy)),
            "K_minus(0.3)": (linear.K_minus(phi, 0.3), 2 / (yy + mp.mpf(0.3) * xy)),
        }
        # C_xy has a simple root at Phi_c, where no floating-point evaluation
        # has a relative error bound: there it is held to 1e-12 of C_xx instead.
        near_root = abs(phi - phi_c) < 1e-2
        for name, fn, r in (("C_xy", linear.C(phi)[0, 1], xy),
                            ("C_inv_xy", linear.C_inv(phi)[0, 1], -xy / det),
                            ("dx_over_dy(1)", linear.dx_over_dy(phi, 1.0), xy / (yy + det))):
            if near_root:
                scale = {"C_xy": xx, "C_inv_xy": xx / det, "dx_over_dy(1)": xx / (yy + det)}[name]
                vals[name] = (fn, r, scale)
            else:
                vals[name] = (fn, r)
        for name, v in vals.items():
            if len(v) == 3:
                e = abs(float((mp.mpf(float(v[0])) - v[1]) / v[2]))
            else:
                e = rel(v[0], v[1])
            worst[name] = max(worst.get(name, 0.0), e)
    bad = {k: v for k, v in worst.items() if v > RTOL}
    assert not bad, f"relative errors above {RTOL}: {bad}"


def test_naive_closed_form_would_fail_small_angles():
    # the reason the series exists: the printed det C loses every digit at 1e-4 rad
    phi = 1e-4
    xx = 1 / (2 * phi**2) - math.cos(phi) / phi**3 * (1.5 * math.sin(phi) - phi * math.cos(phi))
    xy = 1 / (2 * phi**3) + math.cos(phi) / phi**3 * (1 - 1.5 * math.cos(phi) - phi * math.sin(phi))
    yy = 1 / (2 * phi**2) + math.sin(phi) / phi**3 * (-2 + 1.5 * math.cos(phi) + phi * math.sin(phi))
    rx, ry, rz = ref_C(phi)
    assert rel(xx * yy - xy**2, rx * rz - ry**2) > 1e-2
    assert rel(linear.det_C(phi), rx * rz - ry**2) < RTOL


def test_paper_numbers():
    phi_c = linear.phi_c()
    assert abs(math.degrees(phi_c) - 141.55) < 0.005            # paper: ~142 deg
    assert abs(float(ref_C(phi_c)[1])) < 1e-15                    # a root of C_xy to 50 digits
    assert linear.MU_C == pytest.approx(4 / (3 * math.pi), rel=1e-15)
    assert float(linear.mu_fold_pin(math.pi)) == pytest.approx(4 / (3 * math.pi), rel=1e-13)
    assert float(linear.mu_unfold_pin(math.radians(110))) == pytest.approx(0.360, abs=5e-4)
    # limits: 3/128 and 25/(16 Phi) at small Phi
    for phi in (1e-3, 1e-5):
        ratio = linear.K_el(phi, 0.0) / linear.K_el(phi, np.inf)
        assert float(ratio) == pytest.approx(3 / 128, rel=10 * phi**2)
        assert float(linear.mu_unfold_pin(phi) * phi) == pytest.approx(25 / 16, rel=10 * phi**2)
    # K_+(mu=0) = K_el(k=0); K_el(k -> oo) = K_pin
    for phi in (0.3, 2.0):
        assert float(linear.K_plus(phi, 0.0)) == pytest.approx(float(linear.K_el(phi, 0.0)), rel=1e-14)
        k = 1e12    # K_el/K_pin - 1 = O(1/(k det C)): the approach to the limit, not error
        assert float(linear.K_el(phi, k)) == pytest.approx(
            float(linear.K_pin(phi)), rel=2 / (k * float(linear.det_C(phi))))
        assert float(linear.K_el(phi, np.inf)) == float(linear.K_pin(phi))


def test_phase_and_boundaries():
    assert linear.phase(math.radians(110), 0.2) == "unfolding"
    assert linear.phase(math.radians(110), 0.4) == "pinning"
    assert linear.phase(math.radians(170), 0.1) == "folding"
    assert linear.phase(math.radians(170), 0.43) == "pinning"          # above mu_c nothing folds
    mu_b = float(linear.mu_unfold_pin(math.radians(60)))
    assert linear.phase(math.radians(60), mu_b * (1 - 1e-9)) == "unfolding"
    assert linear.phase(math.radians(60), mu_b * (1 + 1e-9)) == "pinning"
    out = linear.phase(np.radians([30, 110, 175]), 0.2)
    assert list(out) == ["unfolding", "unfolding", "folding"]
    # at the boundary the slipping stiffness meets the pinned one
    assert float(linear.K_plus(math.radians(60), mu_b)) == pytest.approx(
        float(linear.K_pin(math.radians(60))), rel=1e-12)


@pytest.mark.parametrize("fn,args,name", [
    (linear.C, (0.0,), "phi"), (linear.C, (-1.0,), "phi"), (linear.K_pin, (4.0,), "phi"),
    (linear.K_pin, (float("nan"),), "phi"), (linear.C, ("x",), "phi"),
    (linear.phase, (1.0, -0.1), "mu"), (linear.phase, (1.0, float("nan")), "mu"),
    (linear.K_el, (1.0, -1.0), "k"), (linear.dx_over_dy, (1.0, float("nan")), "k"),
])
def test_bad_input_names_the_parameter(fn, args, name):
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        fn(*args)
