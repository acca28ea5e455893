"""The parametric estimate's stated uncertainty, term by term, each measured rather than bounded.

* **camera noise**: the Fisher information J^T J of the noise-whitened residuals at the estimate (as the fit gives
  it); checked against the scatter of noisy frames (``tests/system/test_retrieval_methods.py``);
* **model misfit**: where chi^2/dof exceeds 1 the camera term is inflated by sqrt(chi^2/dof) (the Birge ratio: the
  residuals hold more than the camera's noise, so the model does not describe the frames to their noise); the term
  is the part added, camera x sqrt(chi^2/dof - 1);
* **render Monte Carlo noise**: every frame simulated from one render inherits that render's Monte Carlo error in
  the emission layer (the reflections enter the model as the render's own layers, so theirs cancels). The render
  measures it per pixel and bin (the ``emission_variance`` layer: independent groups of the pass's samples,
  :func:`mitsuba_ir.kernel.sensors.render_launches`); propagated exactly through the camera and the fit's linear
  response: var(theta_i) = sum_p var_p (O^T w_i)_p^2, w_i the fit's row (J^T J)^-1 J^T over the whitened pixels;
* **quadrature**: the forward model's sub-pixel quadrature (Gauss-Legendre inside the body, a shifted net on the
  outline: :func:`mitsuba_ir.kernel.inspect.trace_crop`) is refined (n_sub doubled) until one refinement moves no
  parameter by more than ``QUADRATURE_TOL`` of its camera sigma (:func:`converge_quadrature`); the term is that last
  move (the rule's error falls as h^(2 n_sub): the finer rule's is negligible beside it).

* **calibration** (a real array's frames in codes, :func:`~mitsuba_ir.analysis.inversion.problem.band_frames`):
  the radiometric calibration's mean levels carry their views' averaged noise, an error common to every pixel of
  the band, propagated through the fit's linear response (:func:`calibration_sigma`); the per-pixel part of what
  the conversion leaves (the residual fixed pattern, the calibration's noise per pixel, quantisation) is in the
  pixels' noise variance, so in the camera-noise term.

The stated 1-sigma is the five in quadrature; the summary names each (``uncertainty_terms_k``).
"""
from __future__ import annotations

import numpy as np

from mitsuba_ir.analysis.forward import crop_layer
from mitsuba_ir.analysis.inversion.parametric import fit_parametric

#: a refinement of the quadrature that moves every parameter by at most this fraction of its camera-noise sigma ends
#: the refinement (the move is then stated as the quadrature term: <= 1/4 sigma, <= 3 % in quadrature)
QUADRATURE_TOL = 0.25
#: the parameters whose move decides (peak, body temperature, width, eps: the centre's offsets are geometry, their
#: camera sigma a fraction of a millimetre)
CONVERGED_PARAMS = (0, 1, 2, 5)
#: the finest quadrature tried (n_sub x n_sub per pixel inside the body)
N_SUB_MAX = 16
TERMS = ("camera_noise", "model_misfit", "render_monte_carlo", "quadrature", "calibration")


def _sigma(fit) -> np.ndarray:
    return np.sqrt(np.diag(fit.cov))


def converge_quadrature(problem, fit, tol: float = QUADRATURE_TOL, n_max: int = N_SUB_MAX, progress=None):
    """Refine the problem's sub-pixel quadrature until it has converged at the estimate: compare the whitened
    residuals at n_sub and 2 n_sub at the fit, their Gauss-Newton step dtheta = -(J^T J)^-1 J^T dr; where some
    |dtheta_i| > tol sigma_i (i in CONVERGED_PARAMS), refit at 2 n_sub from theta + dtheta and repeat.  Returns (problem, fit, info) with
    info {"n_sub", "converged", "steps": [{"n_sub", "to", "max_shift_over_sigma", "peak_shift_k"}], "term":
    |dtheta| of the last comparison}.

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    fit : ParametricFit
        The fit.
    tol : float
        Tolerance relative to the stated sigma [1].
    n_max : int
        The most sub-samples [1].
    progress : callable, optional
        ``progress(advance, description)``.

    Returns
    -------
    tuple
        (problem, fit, the quadrature's record: ``term`` per parameter [its unit]).
    """
    steps = []
    while True:
        n = int(problem.meta.get("n_sub", 2))
        if 2 * n > n_max:
            last = np.asarray(steps[-1]["shift"]) if steps else np.zeros(len(fit.x))
            return problem, fit, {"n_sub": n, "converged": False, "steps": steps, "term": np.abs(last)}
        finer = problem.with_n_sub(2 * n)
        x = np.asarray(fit.x, float)
        dr = finer.residuals(x) - problem.residuals(x)
        shift = -(fit.cov @ (fit.jac.T @ dr))
        rel = (np.abs(shift) / np.maximum(_sigma(fit), 1e-300))[list(CONVERGED_PARAMS)]
        steps.append({"n_sub": n, "to": 2 * n, "max_shift_over_sigma": float(rel.max()),
                      "peak_shift_k": float(shift[0]), "shift": shift.tolist()})
        if rel.max() <= tol:
            return problem, fit, {"n_sub": n, "converged": True, "steps": steps, "term": np.abs(shift)}
        problem, fit = finer, fit_parametric(finer, x0=x + shift, progress=progress)


def render_noise_sigma(problem, fit) -> np.ndarray | None:
    """(6,) 1-sigma of the parameters from the render's Monte Carlo noise in the emission layer (its
    ``emission_variance``), exact through the camera operator's adjoint; None when a render carries no variance
    (rendered before it was measured, or at 1 spp).

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    fit : ParametricFit
        The fit.

    Returns
    -------
    ndarray or None
        [the parameters' units].
    """
    A = fit.cov @ fit.jac.T  # (6, n_used): d theta = -A r
    var = np.zeros(A.shape[0])
    off = 0
    for b in problem.bands:
        if "emission_variance" not in b.image.layers:
            return None
        v = np.maximum(crop_layer(b.image, "emission_variance").astype(float), 0.0)  # (K, h, w)
        n = int(np.count_nonzero(b.mask))
        for i in range(A.shape[0]):
            y = np.zeros(b.data.shape)
            y[b.mask] = A[i, off:off + n]
            u = b.tau_scale * b.op.adjoint(y / np.sqrt(b.var))  # d theta_i / d (emission per crop pixel and bin)
            var[i] += float(np.sum(v * u * u))
        off += n
    return np.sqrt(var)


def calibration_sigma(problem, fit) -> np.ndarray:
    """(6,) 1-sigma of the parameters from a real array's radiometric calibration: the error of its three mean
    levels (:attr:`~mitsuba_ir.camera.radiometric.RadiometricCalibration.level_sigma_dn`), common to every pixel of
    the band, through the fit's linear response; zeros for the ideal array.

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    fit : ParametricFit
        The fit.

    Returns
    -------
    ndarray
        [the parameters' units].
    """
    A = fit.cov @ fit.jac.T  # (6, n_used): d theta = -A r, r the whitened residuals
    var = np.zeros(A.shape[0])
    off = 0
    for b in problem.bands:
        n = int(np.count_nonzero(b.mask))
        rc = getattr(b, "radiometric", None)
        if rc is not None:
            sens = rc.level_sensitivity(np.maximum(b.data[b.mask], 0.0)) / np.sqrt(b.var[b.mask])  # (3, n)
            for j, sig in enumerate(rc.level_sigma_dn):
                var += (A[:, off:off + n] @ sens[j] * sig) ** 2
        off += n
    return np.sqrt(var)


def stated_uncertainty(problem, fit, quadrature: dict | None = None, render_noise: bool = True) -> dict:
    """The terms (see the module docstring) per parameter and their total: {"terms": {term: {param: sigma}},
    "total": {param: sigma}, "chi2_per_dof", "birge_factor", "render_monte_carlo_known"}.  ``render_noise`` False:
    the frames' emission is not a render's (a sequence's frames come from the forward model itself), no such term;
    ``quadrature`` None: the frames share the model's quadrature, no such term.

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    fit : ParametricFit
        The fit.
    quadrature : dict, optional
        :func:`converge_quadrature`'s record.
    render_noise : bool
        Include the render's Monte Carlo noise.

    Returns
    -------
    dict
        Sigmas per term and parameter [each parameter's unit].
    """
    cam = _sigma(fit)
    chi = fit.chi2_per_dof
    misfit = cam * np.sqrt(max(chi - 1.0, 0.0))
    mc = render_noise_sigma(problem, fit) if render_noise else np.zeros_like(cam)
    quad = np.asarray(quadrature["term"], float) if quadrature is not None else np.zeros_like(cam)
    parts = {"camera_noise": cam, "model_misfit": misfit, "render_monte_carlo": mc if mc is not None else 0.0 * cam,
             "quadrature": quad, "calibration": calibration_sigma(problem, fit)}
    total = np.sqrt(sum(p**2 for p in parts.values()))
    names = problem.law.params
    return {"terms": {k: dict(zip(names, map(float, v))) for k, v in parts.items()},
            "total": dict(zip(names, map(float, total))), "chi2_per_dof": float(chi),
            "birge_factor": float(np.sqrt(max(chi, 1.0))), "render_monte_carlo_known": mc is not None}
