"""The parametric estimator: the scene's Gaussian hot spot, six parameters by trust-region least squares, and its
Fisher information and Cramer-Rao bound."""
from __future__ import annotations

import time

import numpy as np

from mitsuba_ir.analysis.inversion.problem import PARAMS, TwoBandProblem

BOUNDS = ([60.0, 60.0, 0.02, -2.0, -1.0, 0.01], [5000.0, 3000.0, 2.0, 2.0, 1.0, 1.0])


def fit_parametric(problem: TwoBandProblem, x0=None, progress=None) -> dict:
    """Least-squares fit of the six hot-spot parameters (PARAMS) to both bands' frames.

    Returns {"theta": dict, "sigma": dict (1-sigma from the Fisher information at the optimum), "cov": (6, 6),
    "chi2", "dof", "nfev", "seconds", "x0"}."""
    from scipy.optimize import least_squares

    t0 = time.perf_counter()
    x0 = problem.initial_guess() if x0 is None else np.asarray(x0, float)
    x0 = np.clip(x0, np.asarray(BOUNDS[0]) + 1e-9, np.asarray(BOUNDS[1]) - 1e-9)
    n = [0]

    def fun(x):
        n[0] += 1
        if progress is not None:
            progress(n[0])
        return problem.residuals(x)

    sol = least_squares(fun, x0, bounds=BOUNDS, x_scale=[50.0, 5.0, 0.02, 0.02, 0.02, 0.01], method="trf",
                        xtol=1e-10, ftol=1e-12, gtol=1e-10, diff_step=1e-6, max_nfev=400)
    J = sol.jac
    cov = np.linalg.pinv(J.T @ J)
    chi2 = float(np.sum(sol.fun**2))
    dof = int(len(sol.fun) - len(x0))
    return {"theta": dict(zip(PARAMS, map(float, sol.x))), "sigma": dict(zip(PARAMS, map(float, np.sqrt(np.diag(cov))))),
            "cov": cov, "chi2": chi2, "dof": dof, "nfev": int(n[0]), "seconds": time.perf_counter() - t0,
            "x0": dict(zip(PARAMS, map(float, x0))), "success": bool(sol.success), "x": sol.x, "jac": J}


def fisher_information(problem: TwoBandProblem, theta) -> np.ndarray:
    """(6, 6) J^T J of the whitened residuals at ``theta`` (central differences); its inverse bounds the
    covariance of any unbiased estimator (Cramer-Rao) when ``theta`` is the truth and the variances the truth's."""
    x = np.asarray(theta, float)
    steps = np.array([0.05, 0.05, 1e-4, 1e-4, 1e-4, 1e-5])
    cols = []
    for i, h in enumerate(steps):
        e = np.zeros_like(x)
        e[i] = h
        cols.append((problem.residuals(x + e) - problem.residuals(x - e)) / (2 * h))
    J = np.stack(cols, axis=1)
    return J.T @ J


def truth_theta(problem: TwoBandProblem) -> np.ndarray:
    """The scene's own hot spot (its ``gaussian_hotspot`` values) in PARAMS order, centre offsets 0, eps0."""
    t = problem.bands[0].geometry.spot_truth
    if t is None:
        raise ValueError("the scene's temperature texture is not a gaussian_hotspot: no truth to compare with")
    return np.array([t["peak_temperature_k"], t["body_temperature_k"], t["sigma_m"], 0.0, 0.0, problem.eps0])


def cramer_rao(problem: TwoBandProblem, theta_true, scenario=None) -> dict:
    """1-sigma Cramer-Rao bounds of the six parameters at the truth, with the noise variances of the
    noise-free signal (the bound for the parametric model; a lower bound for any unbiased estimator that knows
    the spot is Gaussian)."""
    from mitsuba_ir.camera.noise import noise_terms
    from mitsuba_ir.config.scenario import DEFAULT

    sc = scenario or DEFAULT
    saved = [(b.var, b.data) for b in problem.bands]
    try:
        for b in problem.bands:
            b.var = noise_terms(b.signal_true, problem.integration_time_s, b.op.det, sc)["total"] ** 2
            b.data = b.signal_true
        F = fisher_information(problem, theta_true)
    finally:
        for b, (v, d) in zip(problem.bands, saved):
            b.var, b.data = v, d
    cov = np.linalg.inv(F)
    return dict(zip(PARAMS, map(float, np.sqrt(np.diag(cov)))))


def emission_pass_spp(header) -> int | None:
    """Samples per pixel of the render's emission pass (the header's ``passSpp``; else its ``spp``), None if unknown."""
    for item in str(header.pass_spp or "").split(","):
        name, _, v = item.partition("=")
        if name.strip() == "emission" and v.strip().isdigit():
            return int(v)
    return int(header.spp) if header.spp else None


def sampling_sigma(problem: TwoBandProblem, fit: dict, n_draws: int = 64, seed: int = 0) -> dict | None:
    """1-sigma of the parametric estimate from the sampling of the pixels, which the camera-noise Fisher sigma does
    not contain: the render's Monte Carlo noise (every simulated frame inherits the one render's) and the forward
    model's own quadrature of each pixel (n_sub^2 fixed sub-samples). Per pixel and bin, at the estimate,
    var_k(p) = (<e^2> - <e>^2) (1/spp + 1/n_sub^2) over the pixel's sub-samples e = eps'_k (tau B)_k(T(x)) (the
    within-pixel spread of the spot's emission; the variance of independent samples: an upper bound for the
    render's stratified sampler and the model's stratified sub-samples), through the camera (each draw of the pixel
    noise, O[dL], whitened) and the fit's linear response (cov J^T). Returns {param: sigma} (``n_draws`` draws), or
    None when the render's spp is unknown."""
    from mitsuba_ir.analysis.inversion.problem import PARAMS

    rng = np.random.default_rng(seed)
    x = np.asarray(fit["x"], float)
    A = fit["cov"] @ fit["jac"].T  # (6, n_used)
    draws = np.zeros((n_draws, len(x)))
    off = 0
    for b in problem.bands:
        spp = emission_pass_spp(b.image.header)
        if spp is None:
            return None
        g = b.geometry
        e = (x[5] / problem.eps0) * g.eps * g.planck(problem.hotspot_temperature(g, x))
        # the render's pixel means (spp samples) and the model's (n_sub^2 fixed sub-samples) both sample the pixel
        var = np.maximum(g.pixel_mean(e * e) - g.pixel_mean(e) ** 2, 0.0) * (1.0 / spp + 1.0 / g.samples_per_pixel)
        sd = np.sqrt(var)
        dz = np.stack([(b.tau_scale * b.op(sd * rng.standard_normal(sd.shape)) / np.sqrt(b.var))[b.mask]
                       for _ in range(n_draws)])
        draws += dz @ A[:, off:off + dz.shape[1]].T
        off += dz.shape[1]
    return dict(zip(PARAMS, map(float, np.sqrt(np.mean(draws**2, axis=0)))))
