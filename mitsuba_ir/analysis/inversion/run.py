"""A retrieval end to end: problem, estimator, the thesis' estimator on the same frames, summary and files."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from mitsuba_ir.analysis.inversion.deconvolve import DeconvolutionFit, fit_deconvolve
from mitsuba_ir.analysis.inversion.parametric import ParametricFit, cramer_rao, fit_parametric, truth_theta
from mitsuba_ir.analysis.inversion.problem import TwoBandProblem
from mitsuba_ir.analysis.inversion.texels import InverseFit, choose_smoothness, fit_inverse, texel_index
from mitsuba_ir.analysis.inversion.uncertainty import converge_quadrature, stated_uncertainty
from mitsuba_ir.analysis.retrieval import BandModel, axis_profile, fit_thesis
from mitsuba_ir.config.readout import preset
from mitsuba_ir.config.scenario import RETRIEVAL_INTEGRATION_TIME_S
from mitsuba_ir.physics.hotspot import hotspot_temperature

METHODS = ("parametric", "inverse", "deconvolve")


def profile_model(problem: TwoBandProblem, method: str, fit, z_m) -> np.ndarray:
    """The retrieved temperature [K] on the surface line through the spot centre along the axis at ``z_m``.

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    method : str
        The method.
    fit : ParametricFit, InverseFit or DeconvolutionFit
        Its fit.
    z_m : ndarray
        Positions along the axis [m].

    Returns
    -------
    ndarray
        [K].
    """
    z = np.asarray(z_m, float)
    if method == "parametric":
        th = fit.x
        r2 = (z - th[3]) ** 2 + th[4] ** 2
        return hotspot_temperature(r2, th[0], th[1], th[2])
    grid = fit.grid
    lut = {tuple(k): i for i, k in enumerate(grid.keys)}
    iz = np.floor((z - grid.z_range[0]) / grid.dz).astype(int)
    return np.array([fit.t_texel_k[lut[(i, 0)]] if (i, 0) in lut else fit.t_rest_k for i in iz])


def hit_temperatures(problem: TwoBandProblem, method: str, fit, band: int = 0):
    """Per-hit retrieved temperature [K] (and its 1-sigma for the inverse method, else None).

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    method : str
        The method.
    fit : ParametricFit, InverseFit or DeconvolutionFit
        Its fit.
    band : int
        The band's index.

    Returns
    -------
    t : ndarray
        [K].
    sigma : ndarray or None
        [K].
    """
    g = problem.bands[band].geometry
    if method == "parametric":
        return problem.hotspot_temperature(g, fit.x), None
    if method == "deconvolve":  # each hit takes its FPA pixel's estimate
        op = problem.bands[band].op
        x0, y0, w, h = g.crop
        r = ((g.pixel // w + y0 - op.shift) // op.os) - op.window[0]
        c = ((g.pixel % w + x0 - op.shift) // op.os) - op.window[2]
        t = fit.t_eff_k
        ok = (r >= 0) & (r < t.shape[0]) & (c >= 0) & (c < t.shape[1])
        out = np.zeros(len(r))
        out[ok] = np.nan_to_num(t[r[ok], c[ok]], nan=0.0)
        return out, None
    idx = texel_index(problem, fit.grid, g)
    t = np.where(idx >= 0, fit.t_texel_k[np.maximum(idx, 0)], fit.t_rest_k)
    s = np.where(idx >= 0, fit.sigma_texel_k[np.maximum(idx, 0)], 0.0)
    return t, s


@dataclass(frozen=True)
class RetrievalOptions:
    """How :func:`run` retrieves (besides the method and the integration time).

    ``seed``: of the simulated noisy frames; ``noisy``: False for the noise-free signal; ``frames``: measured frames
    (MWIR, LWIR) [e-] instead of simulated ones; ``smoothness_k``, ``texel_m``: the inverse method's prior [K] (None:
    chosen by the evidence, :func:`~mitsuba_ir.analysis.inversion.texels.choose_smoothness`) and texel size [m]
    (default: one FPA pixel's footprint); ``scenario``: default :data:`mitsuba_ir.config.scenario.DEFAULT`;
    ``tau_scale``, ``path_scale``: the atmosphere the estimators assume, relative to the render's
    (:meth:`TwoBandProblem.from_images`); ``crb``: also the Cramer-Rao bound at the truth; ``scene_xmls``: the
    renders' scene files where they are not the shipped ones; ``presets``: (MWIR, LWIR) real arrays' camera preset
    names (:data:`~mitsuba_ir.config.readout.PRESETS`, each with its NUC): the frames in codes after the NUC,
    converted to electrons by the array's radiometric calibration, its residual fixed pattern and quantisation in
    the stated 1-sigma (:func:`~mitsuba_ir.analysis.inversion.problem.band_frames`)."""

    seed: int = 0
    noisy: bool = True
    frames: object = None
    smoothness_k: float | None = None
    texel_m: float | None = None
    scenario: object = None
    tau_scale: float = 1.0
    path_scale: float = 1.0
    crb: bool = True
    scene_xmls: object = None
    presets: tuple | None = None


_METHOD_TEXT = {"parametric": "parametric Gaussian hot spot (6 parameters), noise-weighted least squares "
                              "through the render's geometry and the camera's blur",
                "inverse": "non-parametric texel temperatures + eps, Gauss-Newton with a smoothness prior, "
                           "through the render's geometry and the camera's blur",
                "deconvolve": "per-band Wiener deconvolution at FPA sampling, then the thesis' two-band fit "
                              "(eq. 4.4) per pixel (a baseline)"}


@dataclass
class InversionResult:
    """A physical retrieval (:func:`run`): the ``problem`` it solved, the estimator's ``fit`` (its own fields by
    ``method``), the true spot's parameters (``truth_theta``, None without a truth), and along the missile's axis
    (FPA ``rows``, ``cols``; ``z_m`` [m] from the spot centre) the truth, the estimate and the thesis' T_eff [K];
    ``summary``: the numbers summary.json holds."""

    problem: TwoBandProblem
    fit: ParametricFit | InverseFit | DeconvolutionFit
    method: str
    truth_theta: tuple | None
    z_m: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    truth_k: np.ndarray | None
    t_k: np.ndarray
    thesis_t_eff_k: np.ndarray
    summary: dict


def run(mwir_image, lwir_image, method: str = "parametric", integration_time_s: float = RETRIEVAL_INTEGRATION_TIME_S,
        options: RetrievalOptions | None = None, progress=None, **option_values) -> InversionResult:
    """Retrieve the hot spot from two rendered bands with ``method`` (METHODS) at ``integration_time_s`` [s]; the
    thesis' estimator on the same frames and pixels alongside (with the same assumed atmosphere).  ``options``: a
    :class:`RetrievalOptions`, or its fields as keywords (``seed=3, noisy=False``).  Returns an
    :class:`InversionResult`.

    Parameters
    ----------
    mwir_image, lwir_image : SpectralImage
        The renders.
    method : str
        A name of METHODS.
    integration_time_s : float
        [s].
    options : RetrievalOptions, optional
        The options.
    progress : callable, optional
        ``progress(advance, description)``.
    **option_values
        :class:`RetrievalOptions` fields as keywords.

    Returns
    -------
    InversionResult
    """
    if options is not None and option_values:
        raise TypeError("run: give options= or option keywords, not both")
    o = options if options is not None else RetrievalOptions(**option_values)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    P = TwoBandProblem.from_images(mwir_image, lwir_image, integration_time_s, o.seed, o.noisy, o.scenario,
                                   frames=o.frames, tau_scale=o.tau_scale, path_scale=o.path_scale,
                                   scene_xmls=o.scene_xmls,
                                   readouts=tuple(preset(n) for n in o.presets) if o.presets else None)
    prof = axis_profile(mwir_image, scenario=o.scenario)
    if method == "parametric":
        P, fit, quad = converge_quadrature(P, fit_parametric(P, progress=progress), progress=progress)
        fit.quadrature, fit.uncertainty = quad, stated_uncertainty(P, fit, quad)
        peak, peak_sig = fit.theta["peak_temperature_k"], fit.uncertainty["total"]["peak_temperature_k"]
        eps, eps_sig = fit.theta["emissivity"], fit.uncertainty["total"]["emissivity"]
    elif method == "inverse":
        if o.smoothness_k is None:
            fit = choose_smoothness(P, texel_m=o.texel_m, progress=progress)
        else:
            fit = fit_inverse(P, texel_m=o.texel_m, smoothness_k=o.smoothness_k, progress=progress)
        peak, peak_sig, eps, eps_sig = fit.peak_temperature_k, fit.peak_sigma_k, fit.emissivity, \
            fit.sigma_emissivity
    if method == "deconvolve":
        fit = fit_deconvolve(P)
        t_model, e_ax = _on_axis(P, prof, fit.t_eff_k), _on_axis(P, prof, fit.eps)
        i0 = int(np.nanargmax(t_model))
        peak, peak_sig, eps, eps_sig = float(t_model[i0]), float("nan"), float(e_ax[i0]), float("nan")
        fit.t_axis_k = t_model
    else:
        t_model = profile_model(P, method, fit, prof["z_m"])
    tt = truth = None
    if P.bands[0].geometry.spot_truth is not None:
        tt = truth_theta(P)
        truth = hotspot_temperature(np.asarray(prof["z_m"]) ** 2, tt[0], tt[1], tt[2])
    th = _thesis_on_axis(P, prof, integration_time_s, o)
    sm = {"method": _METHOD_TEXT[method], "method_name": method, "integration_time_s": integration_time_s,
          "noise": "given frames" if o.frames is not None else ("seeded noisy frames" if o.noisy else "none"),
          "seed": o.seed, "peak_temperature_k": float(peak),
          "peak_temperature_uncertainty_k": float(peak_sig) if math.isfinite(peak_sig) else None,
          "uncertainty_meaning": "1-sigma from the Fisher information (J^T J of the noise-whitened residuals) at the "
                                 "estimate" + ("" if method != "inverse" else
                                               ", posterior with the smoothness prior" + (
                                                   " the evidence chose" if o.smoothness_k is None else " given")),
          "emissivity": float(eps), "emissivity_uncertainty": float(eps_sig) if math.isfinite(eps_sig) else None,
          "thesis_peak_t_eff_k": float(np.nanmax(th)) if np.any(np.isfinite(th)) else None,
          "seconds": float(fit.seconds), "saturated_pixels_dropped": _dropped(P),
          "cameras": ",".join(o.presets) if o.presets else "ideal"}
    sm.update(_method_summary(method, fit, o))
    if truth is not None:
        sm.update(_truth_summary(P, tt, truth, peak, t_model, th, o))
    return InversionResult(P, fit, method, tt, prof["z_m"], prof["rows"], prof["cols"], truth, t_model, th, sm)


def _on_axis(P, prof, field: np.ndarray) -> np.ndarray:
    """A map over the first band's FPA window read at the axis profile's pixels (NaN outside the window)."""
    rr, cc = prof["rows"] - P.bands[0].op.window[0], prof["cols"] - P.bands[0].op.window[2]
    ok = (rr >= 0) & (rr < field.shape[0]) & (cc >= 0) & (cc < field.shape[1])
    out = np.full(len(rr), np.nan)
    out[ok] = field[rr[ok], cc[ok]]
    return out


def _thesis_on_axis(P, prof, integration_time_s: float, o: RetrievalOptions) -> np.ndarray:
    """The thesis' two-band estimator (case 3, with the same assumed atmosphere) on the problem's frames at the
    axis profile's pixels [K] (NaN outside the window)."""

    b1, b2 = P.bands
    r = prof["rows"] - b1.op.window[0]
    c = prof["cols"] - b1.op.window[2]
    inside = (r >= 0) & (r < b1.data.shape[0]) & (c >= 0) & (c < b1.data.shape[1])
    m1, m2 = (BandModel.from_image(b.image, b.op.det, integration_time_s, o.scenario) for b in (b1, b2))
    m1, m2 = (dataclasses.replace(m, tau_atm=m.tau_atm * o.tau_scale, path=m.path * o.path_scale) for m in (m1, m2))
    th = np.full(len(r), np.nan)
    if np.any(inside):
        th[inside] = fit_thesis(np.maximum(b1.data[r[inside], c[inside]], 1.0),
                                np.maximum(b2.data[r[inside], c[inside]], 1.0), m1, m2, 3)[0]
    return th


def _method_summary(method: str, fit, o: RetrievalOptions) -> dict:
    if method == "parametric":
        out = {"parameters": fit.theta, "parameter_uncertainties": fit.sigma,
               "chi2_per_dof": fit.chi2_per_dof}
        u, q = fit.uncertainty, fit.quadrature
        out.update({"parameter_uncertainties": u["total"], "parameter_camera_noise_uncertainties": fit.sigma,
                    "uncertainty_terms_k": {t: u["terms"][t]["peak_temperature_k"] for t in u["terms"]},
                    "render_monte_carlo_measured": u["render_monte_carlo_known"], "birge_factor": u["birge_factor"],
                    "n_sub": q["n_sub"], "quadrature_converged": q["converged"],
                    "quadrature_steps": [{k: v for k, v in st.items() if k != "shift"} for st in q["steps"]],
                    "uncertainty_meaning": "1-sigma of four terms in quadrature (uncertainty_terms_k): the camera noise "
                                           "(Fisher information of the noise-whitened residuals), the model misfit "
                                           "(the camera term x sqrt(chi^2/dof - 1) where chi^2/dof > 1), the render's "
                                           "Monte Carlo noise (its emission_variance layer through the camera and the "
                                           "fit) and the sub-pixel quadrature (the last refinement's move)"})
        return out
    if method == "deconvolve":
        return {"noise_to_signal": fit.nsr, "uncertainty_meaning": "none (a baseline)"}
    return {"texel_m": fit.grid.dz, "texels": int(len(fit.grid.keys)), "smoothness_k": fit.smoothness_k,
            "smoothness_chosen_by": "evidence (type-II maximum likelihood)" if o.smoothness_k is None else "user",
            **({"smoothness_search": [list(x) for x in fit.smoothness_search],
                "smoothness_at_search_bound": fit.smoothness_at_bound} if fit.smoothness_search is not None else {}),
            "rest_of_body_temperature_k": fit.t_rest_k, "iterations": fit.iterations,
            "chi2_data_per_pixel": fit.chi2_data_per_pixel}


def _truth_summary(P, tt, truth, peak, t_model, th, o: RetrievalOptions) -> dict:
    """Errors against the scene's true hot spot, and the Cramer-Rao bound of the true model (atmosphere known)."""
    sm = {"true_peak_temperature_k": float(tt[0]), "peak_error_k": float(peak - tt[0]),
          "rms_error_along_axis_k": float(np.sqrt(np.nanmean((t_model - truth) ** 2))),
          "thesis_rms_error_along_axis_k": float(np.sqrt(np.nanmean((th - truth) ** 2)))}
    if o.crb and o.tau_scale == 1.0 and o.path_scale == 1.0:  # the bound of the true model
        bound = cramer_rao(P, tt)
        sm["crb_peak_temperature_k"] = bound["peak_temperature_k"]
        sm["peak_error_over_crb"] = abs(sm["peak_error_k"]) / bound["peak_temperature_k"]
        sm["crb_meaning"] = ("Cramer-Rao bound of the peak for the 6-parameter Gaussian model at the truth (noise of the "
                             "noise-free signal); any unbiased estimator that knows less has a larger bound")
    return sm


def _dropped(P) -> dict:
    """Per band: the window's pixels left out of the fit (saturated, or not finite)."""
    return {b.band: int(np.size(b.mask) - np.count_nonzero(b.mask)) for b in P.bands}
