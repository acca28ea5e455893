"""The coverage statistics of a retrieval's stated uncertainty (analysis.inversion.coverage): Coverage's fractions,
summary and pooling against draws whose answers are known (Gaussian errors of a known sigma), E|z| against its
integral, the refusals of coverage() before any work."""
from __future__ import annotations

import importlib
import math

import numpy as np
import pytest
from scipy import integrate, stats

from mitsuba_ir.analysis.inversion.uncertainty import TERMS

C = importlib.import_module("mitsuba_ir.analysis.inversion.coverage")  # (the package exports its function coverage)


def _case(n, scale, seed, truth=600.0, terms=True, **extra):
    """n retrievals whose errors are N(0, (scale sigma)^2), sigma 4 K stated: covered when scale is 1."""
    rng = np.random.default_rng(seed)
    sigma = np.full(n, 4.0)
    peaks = truth + scale * sigma * rng.normal(size=n)
    t = {k: np.full(n, 1.0 + j) for j, k in enumerate(TERMS)} if terms else {}
    return C.Coverage("parametric", truth, np.arange(n) * 2 + 1000, peaks, sigma, t, f"case {seed}", dict(extra))


def test_honest_errors_are_covered_68_and_95_percent_and_inflated_ones_are_not():
    ok = _case(40000, 1.0, 1)
    assert ok.within(1.0) == pytest.approx(stats.norm.cdf(1) - stats.norm.cdf(-1), abs=0.006)
    assert ok.within(2.0) == pytest.approx(stats.norm.cdf(2) - stats.norm.cdf(-2), abs=0.004)
    np.testing.assert_array_equal(ok.error_k, ok.peak_k - 600.0)
    np.testing.assert_array_equal(ok.z, ok.error_k / 4.0)
    bad = _case(40000, 2.0, 2)  # errors twice the stated sigma: 38 % and 68 %
    assert bad.within(1.0) == pytest.approx(stats.norm.cdf(0.5) - stats.norm.cdf(-0.5), abs=0.006)
    assert bad.within(2.0) == pytest.approx(stats.norm.cdf(1) - stats.norm.cdf(-1), abs=0.006)
    assert ok.within(0.0) == 0.0 and ok.within(np.inf) == 1.0


def test_the_summary_is_the_draws_statistics():
    c = _case(50, 1.0, 3, n_sub=8, quadrature_converged=True)
    s = c.summary()
    e = c.peak_k - 600.0
    assert s["label"] == "case 3" and s["method"] == "parametric" and s["draws"] == 50 and s["truth_peak_k"] == 600.0
    assert s["mean_error_k"] == pytest.approx(e.mean(), rel=1e-12)
    assert s["scatter_k"] == pytest.approx(np.std(e, ddof=1), rel=1e-12)
    assert s["mean_stated_sigma_k"] == 4.0
    assert s["mean_abs_error_over_sigma"] == pytest.approx(np.mean(np.abs(e)) / 4.0, rel=1e-12)
    assert s["within_1_sigma"] == c.within(1.0) and s["within_2_sigma"] == c.within(2.0)
    assert s["mean_terms_k"] == {k: 1.0 + j for j, k in enumerate(TERMS)}
    assert s["n_sub"] == 8 and s["quadrature_converged"] is True
    one = _case(1, 1.0, 4, terms=False).summary()
    assert one["scatter_k"] == 0.0 and "mean_terms_k" not in one


def test_pooling_sets_the_cases_errors_side_by_side():
    a = _case(30, 1.0, 5, truth=500.0, quadrature_converged=True)
    b = _case(20, 1.5, 6, truth=700.0, quadrature_converged=False)
    p = C.pooled([a, b], "both")
    assert p.label == "both" and p.method == "parametric" and p.truth_k == 0.0
    np.testing.assert_array_equal(p.error_k, np.concatenate([a.error_k, b.error_k]))
    np.testing.assert_array_equal(p.sigma_k, np.concatenate([a.sigma_k, b.sigma_k]))
    np.testing.assert_array_equal(p.seeds, np.concatenate([a.seeds, b.seeds]))
    assert p.within(1.0) == pytest.approx((a.within(1.0) * 30 + b.within(1.0) * 20) / 50, rel=1e-12)
    for t in TERMS:
        np.testing.assert_array_equal(p.terms_k[t], np.concatenate([a.terms_k[t], b.terms_k[t]]))
    assert not p.quadrature_converged() and a.quadrature_converged() and not b.quadrature_converged()
    assert p.extra["parts"] == [a.extra, b.extra]
    assert C.pooled([p, _case(5, 1.0, 7)]).extra["parts"] == [a.extra, b.extra, {}]  # pooled pools again
    assert C.pooled([a, _case(5, 1.0, 8, terms=False)]).terms_k == {}  # terms only where every case has them
    assert C.pooled([a]).label == "pooled"


def test_the_expected_mean_abs_z_is_the_integral_of_abs_z_over_the_normal_density():
    want = integrate.quad(lambda z: abs(z) * math.exp(-0.5 * z * z) / math.sqrt(2 * math.pi), -np.inf, np.inf)[0]
    assert C.expected_mean_abs_z() == pytest.approx(want, rel=1e-10)
    assert np.mean(np.abs(_case(40000, 1.0, 9).z)) == pytest.approx(C.expected_mean_abs_z(), abs=0.01)


def test_coverage_refuses_a_bad_method_or_too_few_draws_before_any_work():
    with pytest.raises(ValueError, match=r"^coverage: method must be one of \('parametric', 'inverse'\), got 'bayes'$"):
        C.coverage(None, None, 10, 1e-3, method="bayes")
    with pytest.raises(ValueError, match=r"^coverage needs at least 2 draws, got 1$"):
        C.coverage(None, None, 1, 1e-3)


def test_the_edges_an_error_of_exactly_k_sigma_two_draws_and_what_the_summary_leaves_out():
    c = C.Coverage("parametric", 600.0, np.array([1, 3]), np.array([604.0, 596.0]), np.array([4.0, 4.0]))
    assert c.within(1.0) == 1.0 and c.within(0.999) == 0.0  # |z| = 1 exactly is within 1 sigma
    s = c.summary()
    assert s["scatter_k"] == pytest.approx(np.std([4.0, -4.0], ddof=1), rel=1e-12)  # two draws: a scatter
    assert c.quadrature_converged()  # a case that says nothing (the inverse method's) converged
    p = C.pooled([c, _case(3, 1.0, 10, quadrature_converged=True)])
    assert "parts" not in p.summary()  # JSON-ready: the parts stay in extra
    assert p.quadrature_converged()
