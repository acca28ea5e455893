"""The parametric estimator's machinery (analysis.inversion.parametric) on problems whose answers are known apart:
a nonlinear two-band model fitted from noise-free data (the truth back, its Fisher sigma from the analytic
Jacobian), a linear one against the least-squares closed form (estimate, covariance, chi^2), a bound that holds the
optimum, the Fisher information of central differences, the truth and the Cramer-Rao bound with the problem's
state restored."""
from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
import pytest

from mitsuba_ir.analysis.inversion import parametric as PF
from mitsuba_ir.analysis.inversion.problem import PARAMS
from mitsuba_ir.analysis.inversion.spots import SpotLaw

LAW = SpotLaw("test", ("a", "b", "c"), ([0.0, -5.0, 0.1], [10.0, 5.0, 3.0]), (1.0, 1.0, 0.1), (1e-4, 1e-4, 1e-5))
T = np.linspace(0.0, 4.0, 60)


def _model(x):
    """Two 'bands' of a nonlinear model: a exp(-t / c) + b and a t exp(-t / c)."""
    a, b, c = x
    return np.concatenate([a * np.exp(-T / c) + b, a * T * np.exp(-T / c)])


def _jacobian(x, s):
    a, b, c = x
    e = np.exp(-T / c)
    d1 = np.column_stack([e, np.ones_like(T), a * T / c**2 * e])
    d2 = np.column_stack([T * e, np.zeros_like(T), a * T**2 / c**2 * e])
    return np.vstack([d1, d2]) / s[:, None]


class _Problem:
    def __init__(self, truth, noise=0.0, seed=0, law=LAW):
        self.law = law
        self.s = np.linspace(0.5, 1.5, 2 * T.size)  # the pixels' noise sigma
        self.y = _model(truth) + noise * self.s * np.random.default_rng(seed).normal(size=2 * T.size)

    def residuals(self, x):
        return (_model(x) - self.y) / self.s

    def initial_guess(self):
        return np.array([5.0, 0.0, 1.0])


def test_noise_free_data_give_the_truth_and_the_fisher_sigma_of_the_analytic_jacobian():
    truth = np.array([3.0, 0.7, 1.3])
    p = _Problem(truth)
    seen = []
    fit = PF.fit_parametric(p, x0=[9.9, 4.0, 0.5], progress=seen.append)
    np.testing.assert_allclose(fit.x, truth, rtol=1e-7)
    assert fit.theta == dict(zip(LAW.params, map(float, fit.x))) and fit.success
    assert fit.chi2 < 1e-12 and fit.dof == 2 * T.size - 3 and fit.chi2_per_dof == fit.chi2 / fit.dof
    J = _jacobian(truth, p.s)
    np.testing.assert_allclose(fit.jac, J, rtol=1e-5, atol=1e-8)
    cov = np.linalg.inv(J.T @ J)
    np.testing.assert_allclose(fit.cov, cov, rtol=1e-4)
    np.testing.assert_allclose([fit.sigma[k] for k in LAW.params], np.sqrt(np.diag(cov)), rtol=1e-4)
    assert fit.x0 == dict(zip(LAW.params, [9.9, 4.0, 0.5]))
    assert seen == list(range(1, fit.nfev + 1)) and fit.nfev > 3  # progress counts every evaluation
    default = PF.fit_parametric(p)  # the problem's own start
    assert default.x0 == dict(zip(LAW.params, [5.0, 0.0, 1.0]))
    np.testing.assert_allclose(default.x, truth, rtol=1e-7)


def test_a_linear_problem_is_the_least_squares_closed_form():
    """Residuals linear in the parameters, with noise: the estimate, its covariance and chi^2 are those of the
    normal equations."""
    rng = np.random.default_rng(4)
    A = rng.normal(size=(90, 3))
    y = A @ np.array([3.0, 0.7, 1.3]) + rng.normal(size=90)
    p = SimpleNamespace(law=LAW, residuals=lambda x: A @ x - y, initial_guess=lambda: np.array([1.0, 0.0, 1.0]))
    fit = PF.fit_parametric(p)
    x = np.linalg.lstsq(A, y, rcond=None)[0]
    np.testing.assert_allclose(fit.x, x, rtol=1e-8)
    r = A @ x - y
    assert fit.chi2 == pytest.approx(float(r @ r), rel=1e-10) and fit.dof == 87
    np.testing.assert_allclose(fit.cov, np.linalg.inv(A.T @ A), rtol=1e-6)


def test_a_bound_holds_the_optimum_and_a_start_outside_is_moved_inside():
    # (no "cli" in this test's name: `make mutation` deselects -k "not cli")
    truth = np.array([3.0, 0.7, 1.3])
    law = SpotLaw("b", ("a", "b", "c"), ([0.0, -5.0, 0.1], [2.5, 5.0, 3.0]), (1.0, 1.0, 0.1), (1e-4, 1e-4, 1e-5))
    p = _Problem(truth, law=law)
    t0 = time.perf_counter()
    fit = PF.fit_parametric(p, x0=[7.0, 0.7, -4.0])
    elapsed = time.perf_counter() - t0
    assert fit.x0["a"] == pytest.approx(2.5 - 1e-9, abs=1e-12) and fit.x0["a"] < 2.5  # just inside the bounds
    assert fit.x0["c"] == pytest.approx(0.1 + 1e-9, abs=1e-12) and fit.x0["c"] > 0.1
    assert fit.x[0] == pytest.approx(2.5, abs=1e-9)  # the optimum beyond it: held at it
    assert fit.chi2 > 1.0
    assert 0.0 < fit.seconds <= elapsed  # the fit's own wall time


def test_the_fisher_information_is_j_transpose_j_of_central_differences():
    x = np.array([3.0, 0.7, 1.3])
    p = _Problem(x)
    J = _jacobian(x, p.s)
    np.testing.assert_allclose(PF.fisher_information(p, x), J.T @ J, rtol=1e-6)
    # a linear problem: central differences are exact at any step
    lin = SimpleNamespace(law=SimpleNamespace(steps=(0.3, 2.0)), residuals=lambda z: np.array([[1.0, 2.0], [0.5, -1.0],
                                                                                              [3.0, 0.0]]) @ z)
    M = np.array([[1.0, 2.0], [0.5, -1.0], [3.0, 0.0]])
    np.testing.assert_allclose(PF.fisher_information(lin, [0.1, -0.2]), M.T @ M, rtol=1e-12)


def _rao_problem():
    """Six parameters, linear: data = G theta; the residuals whitened by the bands' variances."""
    rng = np.random.default_rng(8)
    G = [rng.normal(size=(20, 6)), rng.normal(size=(25, 6))]
    truth = np.array([700.0, 300.0, 0.1, 0.0, 0.0, 0.5])
    model = SimpleNamespace(noise=lambda s: {"total": np.sqrt(np.abs(s) + 4.0)})
    bands = [SimpleNamespace(signal_true=g @ truth, data=g @ truth + 3.0, var=np.full(len(g), 9.0),
                             op=SimpleNamespace(model=model), geometry=SimpleNamespace(spot_truth=None)) for g in G]

    def residuals(x):
        return np.concatenate([(g @ x - b.data) / np.sqrt(b.var) for g, b in zip(G, bands)])

    law = SimpleNamespace(steps=(0.05, 0.05, 1e-4, 1e-4, 1e-4, 1e-5))
    return SimpleNamespace(bands=bands, residuals=residuals, law=law, eps0=0.5), G, truth


def test_the_cramer_rao_bound_uses_the_noise_free_signals_variances_and_restores_the_problem():
    p, G, truth = _rao_problem()
    before = [(b.var.copy(), b.data.copy()) for b in p.bands]
    got = PF.cramer_rao(p, truth)
    W = [np.diag(1.0 / (np.abs(g @ truth) + 4.0)) for g in G]  # the model's variance of the noise-free signal
    F = sum(g.T @ w @ g for g, w in zip(G, W))
    np.testing.assert_allclose([got[k] for k in PARAMS], np.sqrt(np.diag(np.linalg.inv(F))), rtol=1e-6)
    for b, (v, d) in zip(p.bands, before):
        np.testing.assert_array_equal(b.var, v)
        np.testing.assert_array_equal(b.data, d)
    # restored when the information cannot be formed either

    def broken(x):
        raise ValueError("temperature outside the tables")

    p.residuals = broken
    with pytest.raises(ValueError, match="outside the tables"):
        PF.cramer_rao(p, truth)
    for b, (v, d) in zip(p.bands, before):
        np.testing.assert_array_equal(b.var, v)
        np.testing.assert_array_equal(b.data, d)


def test_the_truth_is_the_scenes_hot_spot_and_a_texture_without_one_is_refused():
    p, _, _ = _rao_problem()
    with pytest.raises(ValueError, match="^the scene's temperature texture is not a gaussian_hotspot: no truth to "
                                         "compare with$"):
        PF.truth_theta(p)
    p.bands[0].geometry.spot_truth = {"peak_temperature_k": 812.0, "body_temperature_k": 301.0, "sigma_m": 0.15}
    np.testing.assert_array_equal(PF.truth_theta(p), [812.0, 301.0, 0.15, 0.0, 0.0, 0.5])
