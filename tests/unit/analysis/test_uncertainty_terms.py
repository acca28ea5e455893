"""The parametric estimate's stated uncertainty, term by term (analysis.inversion.uncertainty), on a linear problem
whose answers are known apart: the render-noise and calibration terms against Monte Carlo draws of the errors they
propagate (and the explicit matrices), the misfit's Birge inflation, the quadrature's refinement loop against the
closed-form residuals of a rule whose error falls as 1/n^2, the total in quadrature."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from mitsuba_ir.analysis.inversion import uncertainty as U

K, H, W = 2, 3, 4  # the emission cube of a band: bins x crop rows x crop columns
NY, NX = 5, 6  # its FPA window
P = 6  # parameters (as the spot law's: CONVERGED_PARAMS index them)


class _Op:
    """A band's camera operator as a matrix from the (K, H, W) emission to the (NY, NX) window."""

    def __init__(self, O):
        self.O = O

    def __call__(self, e):
        return (self.O @ e.ravel()).reshape(NY, NX)

    def adjoint(self, y):
        return (self.O.T @ y.ravel()).reshape(K, H, W)


class _Calibration:
    """A real array's three mean levels: the data move by sens_j(data) per DN of level j."""

    level_sigma_dn = (0.7, 1.3, 0.4)

    def level_sensitivity(self, s):
        return np.stack([np.ones_like(s), 1e-3 * s, np.sqrt(s + 1.0)])


def _band(rng, variance=True, calibration=False):
    mask = rng.random((NY, NX)) > 0.25
    layers = {"emission_variance": rng.uniform(0.5, 2.0, (K, H, W))} if variance else {}
    image = SimpleNamespace(layers=layers, header=SimpleNamespace(crop=(0, 0, W, H)))
    data = rng.uniform(50.0, 150.0, (NY, NX))
    data[:2] = rng.uniform(-1.0, 1.0, (2, NX))  # dark pixels: below one DN, some below zero (clipped at 0)
    b = SimpleNamespace(mask=mask, var=rng.uniform(1.0, 3.0, (NY, NX)), data=data,
                        tau_scale=0.6, op=_Op(rng.normal(size=(NY * NX, K * H * W))), image=image)
    if calibration:
        b.radiometric = _Calibration()
    return b


def _problem(rng, **kw):
    bands = [_band(rng, **kw) for _ in range(3)]  # three: each band's slice of the residuals in its place
    n = sum(int(b.mask.sum()) for b in bands)
    J = rng.normal(size=(n, P))
    law = SimpleNamespace(params=tuple(f"p{i}" for i in range(P)))
    fit = SimpleNamespace(x=rng.normal(size=P), jac=J, cov=np.linalg.inv(J.T @ J), chi2_per_dof=1.0)
    return SimpleNamespace(bands=bands, law=law), fit


def _linear_response(problem, fit):
    """d theta / d (whitened residuals) = -(J^T J)^-1 J^T, split per band."""
    A = fit.cov @ fit.jac.T
    out, off = [], 0
    for b in problem.bands:
        n = int(b.mask.sum())
        out.append(A[:, off:off + n])
        off += n
    return out


def test_the_render_noise_term_is_the_scatter_of_the_estimate_under_the_emission_layers_noise():
    rng = np.random.default_rng(11)
    problem, fit = _problem(rng)
    got = U.render_noise_sigma(problem, fit)
    # the explicit matrices: theta moves by -A (tau O e)[mask] / sqrt(var) for an emission error e
    maps = []
    for b, A in zip(problem.bands, _linear_response(problem, fit)):
        M = -A @ (b.tau_scale * b.op.O[b.mask.ravel()] / np.sqrt(b.var[b.mask])[:, None])  # (P, K H W)
        maps.append((M, b.image.layers["emission_variance"].ravel()))
    want = np.sqrt(sum((M**2) @ v for M, v in maps))
    np.testing.assert_allclose(got, want, rtol=1e-10)
    # Monte Carlo: independent emission errors of that variance in both bands
    n = 40000
    d = sum(M @ (np.sqrt(v)[:, None] * rng.normal(size=(v.size, n))) for M, v in maps)
    np.testing.assert_allclose(d.std(axis=1), got, rtol=0.025)
    problem.bands[2].image.layers.clear()  # a render that measured no variance: unknown
    assert U.render_noise_sigma(problem, fit) is None


def test_the_calibration_term_is_the_scatter_under_the_levels_errors_common_to_a_band():
    rng = np.random.default_rng(12)
    problem, fit = _problem(rng, calibration=True)
    got = U.calibration_sigma(problem, fit)
    n = 40000
    d = np.zeros((P, n))
    for b, A in zip(problem.bands, _linear_response(problem, fit)):
        sens = b.radiometric.level_sensitivity(np.clip(b.data[b.mask], 0.0, None))  # (3, n_pix) per DN
        for j, sig in enumerate(b.radiometric.level_sigma_dn):
            dn = sig * rng.normal(size=n)  # one error for the whole band per draw
            d -= (A @ (sens[j] / np.sqrt(b.var[b.mask])))[:, None] * dn[None, :]
    np.testing.assert_allclose(d.std(axis=1), got, rtol=0.025)
    ideal, fit0 = _problem(np.random.default_rng(12))
    assert np.all(U.calibration_sigma(ideal, fit0) == 0)
    # one band ideal: it adds nothing
    del problem.bands[1].radiometric
    part = U.calibration_sigma(problem, fit)
    assert np.all(part < got) and np.all(part > 0)


@pytest.mark.parametrize("chi2", [0.6, 1.0, 2.5])
def test_the_stated_total_is_the_terms_in_quadrature_with_the_misfit_inflating_the_camera_term(chi2):
    rng = np.random.default_rng(13)
    problem, fit = _problem(rng, calibration=True)
    fit.chi2_per_dof = chi2
    quad = {"term": rng.uniform(0.0, 0.3, P)}
    s = U.stated_uncertainty(problem, fit, quad)
    cam = np.sqrt(np.diag(fit.cov))
    names = problem.law.params
    t = {k: np.array([s["terms"][k][n] for n in names]) for k in U.TERMS}
    assert set(s["terms"]) == set(U.TERMS)
    np.testing.assert_allclose(t["camera_noise"], cam, rtol=1e-12)
    np.testing.assert_allclose(t["camera_noise"] ** 2 + t["model_misfit"] ** 2, cam**2 * max(chi2, 1.0), rtol=1e-12)
    np.testing.assert_allclose(t["render_monte_carlo"], U.render_noise_sigma(problem, fit), rtol=1e-12)
    np.testing.assert_allclose(t["calibration"], U.calibration_sigma(problem, fit), rtol=1e-12)
    np.testing.assert_array_equal(t["quadrature"], quad["term"])
    total = np.array([s["total"][n] for n in names])
    np.testing.assert_allclose(total, np.sqrt(sum(v**2 for v in t.values())), rtol=1e-12)
    assert s["chi2_per_dof"] == chi2 and s["birge_factor"] == pytest.approx(np.sqrt(max(chi2, 1.0)), rel=1e-12)
    assert s["render_monte_carlo_known"] is True
    # the frames are the model's own (no render noise) and share its quadrature: those terms are zero
    s2 = U.stated_uncertainty(problem, fit, None, render_noise=False)
    assert all(v == 0.0 for k in ("render_monte_carlo", "quadrature") for v in s2["terms"][k].values())
    assert s2["render_monte_carlo_known"] is True
    for b in problem.bands:
        b.image.layers.clear()
    s3 = U.stated_uncertainty(problem, fit, None)
    assert s3["render_monte_carlo_known"] is False and all(v == 0.0 for v in s3["terms"]["render_monte_carlo"].values())


class _Quadrature:
    """A linear problem whose quadrature at n_sub adds c / n_sub^2 to the residuals (Gauss-Legendre's error falls
    faster; the loop only needs it to fall): residuals(x) = J x - y + c / n^2; n None: a problem that does not say
    (the default rule, 2)."""

    def __init__(self, J, y, c, n):
        self.J, self.y, self.c, self.meta = J, y, c, ({} if n is None else {"n_sub": n})

    def residuals(self, x):
        return self.J @ x - self.y + self.c / self.meta.get("n_sub", 2) ** 2

    def with_n_sub(self, n):
        return _Quadrature(self.J, self.y, self.c, n)

    def fit(self, x0=None, progress=None):
        x = np.linalg.lstsq(self.J, self.y - self.c / self.meta.get("n_sub", 2) ** 2, rcond=None)[0]
        return SimpleNamespace(x=x, jac=self.J, cov=np.linalg.inv(self.J.T @ self.J), chi2_per_dof=1.0)


@pytest.mark.parametrize("scale, n0", [(1.0, 2), (30.0, None), (1e4, 2)])
def test_the_quadrature_is_refined_until_a_doubling_moves_no_parameter_by_more_than_the_tolerance(monkeypatch, scale,
                                                                                                n0):
    rng = np.random.default_rng(14)
    J = rng.normal(size=(80, P))
    c = scale * rng.normal(size=80)
    prob = _Quadrature(J, rng.normal(size=80), c, n0)
    refits = []

    def refit(p, x0=None, progress=None):  # each refit starts from the step's prediction, with the caller's progress
        refits.append((p.meta["n_sub"], np.array(x0), progress))
        return p.fit(x0)

    monkeypatch.setattr(U, "fit_parametric", refit)
    fit = prob.fit()
    sigma = np.sqrt(np.diag(fit.cov))
    tick = object()
    out_p, out_fit, info = U.converge_quadrature(prob, fit, tol=0.25, n_max=16, progress=tick)
    # what each doubling n -> 2n moves: the least-squares answer's change (exact: the problem is linear)
    expected, n = [], 2
    while 2 * n <= 16:
        shift = -(fit.cov @ (J.T @ (c / (2 * n) ** 2 - c / n**2)))
        expected.append((n, shift))
        if np.max(np.abs(shift)[list(U.CONVERGED_PARAMS)] / sigma[list(U.CONVERGED_PARAMS)]) <= 0.25:
            break
        n *= 2
    assert [s["n_sub"] for s in info["steps"]] == [e[0] for e in expected]
    assert [s["to"] for s in info["steps"]] == [2 * e[0] for e in expected]
    for s, (_, shift) in zip(info["steps"], expected):
        np.testing.assert_allclose(s["shift"], shift, rtol=1e-8, atol=1e-12 * scale)
        assert s["peak_shift_k"] == pytest.approx(shift[0], rel=1e-8, abs=1e-12 * scale)
        rel = np.abs(shift)[list(U.CONVERGED_PARAMS)] / sigma[list(U.CONVERGED_PARAMS)]
        assert s["max_shift_over_sigma"] == pytest.approx(rel.max(), rel=1e-8)
    last = expected[-1]
    done = np.max(np.abs(last[1])[list(U.CONVERGED_PARAMS)] / sigma[list(U.CONVERGED_PARAMS)]) <= 0.25
    assert info["converged"] is bool(done)
    np.testing.assert_allclose(info["term"], np.abs(last[1]), rtol=1e-8, atol=1e-12 * scale)
    assert info["n_sub"] == (last[0] if done else 16) and out_p.meta["n_sub"] == info["n_sub"]
    # the fit returned is the one at the problem returned (refitted after every refinement that moved too much)
    np.testing.assert_allclose(out_fit.x, out_p.fit().x, rtol=1e-8, atol=1e-12 * scale)
    if scale == 1e4:
        assert not info["converged"]  # 1/n^2 falls too slowly for this error within 16
    # a refit after every comparison that moved too much, at the finer rule, from theta + dtheta (the exact answer
    # for this linear problem), with the caller's progress
    moved = expected[:-1] if done else expected
    assert [r[0] for r in refits] == [2 * e[0] for e in moved]
    x = fit.x
    for (n2, x0, prog), (_, shift) in zip(refits, moved):
        np.testing.assert_allclose(x0, x + shift, rtol=1e-8, atol=1e-12 * scale)
        assert prog is tick
        x = _Quadrature(J, prob.y, c, n2).fit().x
        np.testing.assert_allclose(x0, x, rtol=1e-8, atol=1e-10 * scale)  # linear: the prediction is the answer


def test_the_refinements_move_is_the_finer_rules_and_not_the_fits_remaining_gradient():
    """dtheta = -(J^T J)^-1 J^T (r_2n - r_n) at the given estimate: a fit that stopped short of its optimum (J^T r_n
    != 0) still reports the refinement's move alone."""
    rng = np.random.default_rng(15)
    J = rng.normal(size=(60, P))
    c = rng.normal(size=60)
    prob = _Quadrature(J, rng.normal(size=60), c, 4)
    fit = prob.fit()
    fit.x = fit.x + 0.5 * rng.normal(size=P)  # not at the optimum
    _, _, info = U.converge_quadrature(prob, fit, tol=1e9, n_max=8)
    want = -(fit.cov @ (J.T @ (c / 64 - c / 16)))
    np.testing.assert_allclose(info["steps"][0]["shift"], want, rtol=1e-10)


def test_no_refinement_past_the_finest_rule():
    J = np.eye(P)
    prob = _Quadrature(J, np.zeros(P), np.zeros(P), 16)
    fit = prob.fit()
    p, f, info = U.converge_quadrature(prob, fit, n_max=16)
    assert p is prob and f is fit and info == {"n_sub": 16, "converged": False, "steps": [], "term": pytest.approx(np.zeros(P))}
