"""The inverse retrieval's smoothness search: the evidence's slope in ln(smoothness) against finite differences of
the Laplace evidence itself, and the search's answer against the evidence's maximum found without slopes, on a small
problem of the same form as the texel fit (positive temperatures T = exp(u) seen through a linear map with Gaussian
noise, a first-difference prior (T_i - T_j) / s on a chain), solved to machine precision."""
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import least_squares, minimize_scalar

from mitsuba_ir.analysis.inversion import texels as TX

N, M, SIGMA = 24, 30, 20.0


@pytest.fixture(scope="module")
def toy():
    rng = np.random.default_rng(3)
    a = rng.uniform(0, 1, (M, N)) * np.exp(-np.abs(np.arange(M)[:, None] * N / M - np.arange(N)[None]) / 2)
    t_true = 400 + 300 * np.exp(-((np.arange(N) - 10) / 4.0) ** 2)
    y = a @ t_true + SIGMA * rng.standard_normal(M)
    pi = np.arange(N - 1)
    pj = pi + 1
    rank = TX._prior_rank(N, pi, pj)

    def res(u, s):
        t = np.exp(u)
        return np.concatenate([(a @ t - y) / SIGMA, (t[pi] - t[pj]) / s])

    def jac(u, s):
        t = np.exp(u)
        jp = np.zeros((N - 1, N))
        jp[pi, pi], jp[pi, pj] = t[pi] / s, -t[pj] / s
        return np.vstack([a * t[None] / SIGMA, jp])

    def fit(s):
        """The optimum at smoothness s [K], its Laplace log-evidence (the texel fit's expression) and slope."""
        u = least_squares(res, np.full(N, math.log(500.0)), jac=jac, args=(s,), xtol=1e-15, ftol=1e-15, gtol=1e-15,
                          method="lm").x
        r, j = res(u, s), jac(u, s)
        h = j.T @ j
        log_ev = -0.5 * r @ r - 0.5 * np.linalg.slogdet(h)[1] + u.sum() - rank * math.log(s)
        slope, gamma = TX.evidence_slope(np.exp(u), np.linalg.inv(h), pi, pj, s, rank)
        return SimpleNamespace(log_evidence=log_ev, evidence_slope=slope, prior_gamma=gamma)

    return SimpleNamespace(fit=fit, rank=rank)


@pytest.mark.parametrize("s", [5.0, 20.0, 60.0, 200.0])
def test_evidence_slope_is_the_derivative_of_the_laplace_evidence(toy, s):
    """Against central differences of the evidence of optima at s e^(+-h): exact for a model linear in T (the
    optimum's shift drops out, texels.evidence_slope; the shift's own term, 0.1-0.7 here, would fail this), where
    the slope ranges over -16 ... 337; the prior's gamma (the directions the prior decides) lies between 0 and the
    prior's rank."""
    h = 1e-3
    fd = (toy.fit(s * math.exp(h)).log_evidence - toy.fit(s * math.exp(-h)).log_evidence) / (2 * h)
    f = toy.fit(s)
    assert f.evidence_slope == pytest.approx(fd, abs=2e-3 + 1e-5 * abs(fd))
    assert 0 < f.prior_gamma < toy.rank


def test_the_search_finds_the_evidence_maximum_in_a_few_fits(toy):
    """From 20 K over 1-1000 K: the chosen ln(smoothness) within the tolerance (0.1) of the evidence's maximum found
    by a bounded scalar search on the evidence alone, in at most 3 fits (4 from any start); the best fit is the chosen one."""
    ref = minimize_scalar(lambda x: -toy.fit(math.exp(x)).log_evidence, bounds=(0.0, math.log(1000.0)),
                          method="bounded", options={"xatol": 1e-4}).x
    fits, at_bound = TX.search_log_smoothness(lambda x: toy.fit(math.exp(x)), math.log(20.0), 0.0,
                                              math.log(1000.0), xatol=0.1)
    best = max(fits, key=lambda x: fits[x].log_evidence)
    assert abs(best - ref) < 0.1 and not at_bound
    assert len(fits) <= 3
    # the same from the far side (1000 K), and a range whose top lies below the maximum: stopped at the bound
    fits, _ = TX.search_log_smoothness(lambda x: toy.fit(math.exp(x)), math.log(1000.0), 0.0, math.log(1000.0))
    for x0 in (0.0, 1.0, 2.0, 5.0, 6.0):  # from anywhere in the range: 2-4 fits
        f2, _ = TX.search_log_smoothness(lambda x: toy.fit(math.exp(x)), x0, 0.0, math.log(1000.0))
        assert len(f2) <= 4 and abs(max(f2, key=lambda x: f2[x].log_evidence) - ref) < 0.1, x0
    assert abs(max(fits, key=lambda x: fits[x].log_evidence) - ref) < 0.1
    top = ref - 1.0
    fits, at_bound = TX.search_log_smoothness(lambda x: toy.fit(math.exp(x)), math.log(5.0), 0.0, top)
    assert at_bound and max(fits) == top
