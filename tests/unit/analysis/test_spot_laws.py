"""The hot spot's parametric laws (analysis.inversion.spots): the Gaussian against its formula, the heated spot's
Student-t form against the Gamma scale mixture of Gaussians it stands for (by quadrature) and its two limits, the
starts and the parameter tables' shapes."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, stats

from mitsuba_ir.analysis.inversion import spots as S

RNG = np.random.default_rng(21)
DA, DL = RNG.normal(0.0, 0.2, 50), RNG.normal(0.0, 0.1, 50)  # offsets along and across the axis [m]


def _theta(sigma=0.12, lateral=0.07, kappa=2.5):
    return np.array([800.0, 300.0, sigma, 0.01, -0.02, 0.5, lateral, math.log(kappa)])


def test_the_gaussian_law_is_exp_of_minus_r2_over_two_sigma2():
    th = _theta()[:6]
    np.testing.assert_allclose(S.GAUSSIAN.weight(DA, DL, th), np.exp(-(DA**2 + DL**2) / (2 * 0.12**2)), rtol=1e-12)


@pytest.mark.parametrize("kappa", [0.4, 1.0, 2.5, 30.0])
def test_the_heated_law_is_the_gamma_scale_mixture_of_elliptical_gaussians(kappa):
    """w(rho) = E_s[exp(-s rho^2 / 2)], s ~ Gamma(kappa, 1 / kappa) (mean 1: the precisions of the mixed Gaussians),
    rho^2 = (d_a / sigma_a)^2 + (d_l / sigma_l)^2: integrated numerically, not by the Laplace transform the law uses."""
    th = _theta(kappa=kappa)
    got = S.HEATED.weight(DA, DL, th)
    rho2 = (DA / 0.12) ** 2 + (DL / 0.07) ** 2
    g = stats.gamma(a=kappa, scale=1.0 / kappa)
    want = [integrate.quad(lambda s, r=r: g.pdf(s) * math.exp(-0.5 * s * r), 0, np.inf, limit=200)[0] for r in rho2]
    np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-12)
    assert S.HEATED.weight(np.zeros(1), np.zeros(1), th)[0] == 1.0  # the peak at the centre
    # axial and lateral widths apart: a lateral offset of sigma_l weighs what an axial one of sigma_a does
    np.testing.assert_allclose(S.HEATED.weight(np.array([0.12]), np.array([0.0]), th),
                               S.HEATED.weight(np.array([0.0]), np.array([0.07]), th), rtol=1e-14)


def test_the_heated_law_tends_to_the_gaussian_and_kappa_one_is_the_cauchy_like_flank():
    big = _theta(lateral=0.12, kappa=1e7)
    # w = exp(-x + x^2 / (2 kappa) ...), x = rho^2 / 2: relative x^2 / (2 kappa), 3e-6 at rho 4
    np.testing.assert_allclose(S.HEATED.weight(DA, DL, big), S.GAUSSIAN.weight(DA, DL, big[:6]), rtol=1e-5, atol=1e-12)
    one = _theta(kappa=1.0)
    rho2 = (DA / 0.12) ** 2 + (DL / 0.07) ** 2
    np.testing.assert_allclose(S.HEATED.weight(DA, DL, one), 1.0 / (1.0 + rho2 / 2.0), rtol=1e-12)
    # heavier flanks than the Gaussian of the same width at every kappa
    far = np.array([0.3]), np.array([0.0])
    assert S.HEATED.weight(*far, _theta(kappa=3.0))[0] > S.GAUSSIAN.weight(*far, _theta()[:6])[0]


def test_the_starts_and_the_tables():
    x6 = _theta()[:6]
    np.testing.assert_array_equal(S.GAUSSIAN.start(x6), x6)
    h = S.HEATED.start(list(x6))
    np.testing.assert_allclose(h, np.concatenate([x6, [x6[2], math.log(8.0)]]), rtol=0)  # round, kappa 8
    assert S.HEATED.params[:6] == S.GAUSSIAN.params == S.GAUSSIAN_PARAMS and S.GAUSSIAN_PARAMS[5] == "emissivity"
    assert S.SPOT_LAWS == {"gaussian": S.GAUSSIAN, "heated": S.HEATED}
    for law in S.SPOT_LAWS.values():
        lo, hi = (np.asarray(b) for b in law.bounds)
        n = len(law.params)
        assert lo.shape == hi.shape == (n,) and len(law.x_scale) == len(law.steps) == n
        assert np.all(lo < hi) and np.all(np.asarray(law.steps) > 0) and np.all(np.asarray(law.x_scale) > 0)
        start = law.start(x6)
        assert np.all(lo <= start) and np.all(start <= hi), law.name  # the starts lie within the bounds
    np.testing.assert_array_equal(np.asarray(S.HEATED.bounds[0][:6]), np.asarray(S.GAUSSIAN.bounds[0]))
    np.testing.assert_array_equal(np.asarray(S.HEATED.bounds[1][:6]), np.asarray(S.GAUSSIAN.bounds[1]))
    # kappa from 0.3 (heavier flanks than a Cauchy) to 1e4 (the Gaussian within 1e-4 out to 3 sigma)
    k_lo, k_hi = math.exp(S.HEATED.bounds[0][7]), math.exp(S.HEATED.bounds[1][7])
    assert k_lo < 1.0 and k_hi == pytest.approx(1e4)
    th = _theta(lateral=0.12, kappa=k_hi)
    r = np.linspace(0, 0.36, 20)
    np.testing.assert_allclose(S.HEATED.weight(r, 0 * r, th), S.GAUSSIAN.weight(r, 0 * r, th[:6]), atol=1e-4)
