"""Hot-spot temperature retrieval with the optics in the forward model: estimators that work where the
thesis' per-pixel least squares fails (section 4.3).

The data are the two camera frames (MWIR InSb, LWIR HgCdTe) of one scene; the model of FPA pixel q in band b is
(:mod:`mitsuba_ir.analysis.forward`: the render's own geometry and the camera's own linear chain)::

    S_b,q(T, eps) = S_bg + O_b[ alpha (L_path,t - L_path,s) ]                     known atmosphere (case 3)
                  + (eps / eps0) O_b[ <eps'_k (tau B)_k(T(x_s))>_s ]              emission of the target
                  + ((1 - eps) / (1 - eps0)) O_b[ L_refl ]                        reflected environment

O_b the camera operator (blur, QE, FPA sum), eps' the scene's directional emissivity (eps0 its hemispherical
value at the scene's nominal material) scaled by eps / eps0, L_refl the render's reflection layers (the
environment and the lobe shape are known, the reflectance 1 - eps is not).  The misfit is noise-weighted: the
variance of pixel q is the camera's seven-term noise model at the measured signal (no truth used).

Estimators
----------
* :func:`fit_parametric` -- the scene's Gaussian hot spot, T = T_body + (T_peak - T_body) exp(-r^2 / 2 sigma^2),
  with free peak, body temperature, width, centre (along the axis and across it on the surface) and eps:
  six parameters by trust-region least squares (scipy); the covariance from the Jacobian (Fisher information),
  and the stated uncertainty's other measured terms (:mod:`~mitsuba_ir.analysis.inversion.uncertainty`: model
  misfit, the render's Monte Carlo noise, the converged sub-pixel quadrature).
* :func:`fit_inverse` -- a non-parametric temperature field: piecewise-constant texels in (axial position,
  azimuth) around the spot plus one temperature for the rest of the body, and eps; T = exp(u) keeps temperatures
  positive; a first-difference smoothness prior; Gauss-Newton with Levenberg damping on the exact Jacobian
  (a precomputed linear map texel -> FPA pixel per bin: the fixed-geometry alternative to AD); the smoothness
  chosen by the evidence (:func:`choose_smoothness`) unless given.
* :func:`cramer_rao` -- the bound on the peak temperature from the Fisher information at the truth.

Units: K, m, s; signals in electrons.
"""
from mitsuba_ir.analysis.inversion.ad import AD_PARAMS, ad_misfit
from mitsuba_ir.analysis.inversion.coverage import Coverage, coverage, pooled
from mitsuba_ir.analysis.inversion.deconvolve import DeconvolutionFit, fit_deconvolve, fpa_psf
from mitsuba_ir.analysis.inversion.parametric import (
                                                  BOUNDS,
                                                  ParametricFit,
                                                  cramer_rao,
                                                  fisher_information,
                                                  fit_parametric,
                                                  truth_theta,
)
from mitsuba_ir.analysis.inversion.problem import PARAMS, BandData, TwoBandProblem, refl_factor
from mitsuba_ir.analysis.inversion.run import (
                                                  METHODS,
                                                  InversionResult,
                                                  RetrievalOptions,
                                                  hit_temperatures,
                                                  profile_model,
                                                  run,
)
from mitsuba_ir.analysis.inversion.texels import (
                                                  InverseFit,
                                                  TexelGrid,
                                                  TexelOperator,
                                                  apparent_field,
                                                  choose_smoothness,
                                                  fit_inverse,
                                                  texel_grid,
                                                  texel_index,
                                                  texel_operator,
                                                  texel_start,
                                                  texel_truth,
)
from mitsuba_ir.analysis.inversion.uncertainty import converge_quadrature, render_noise_sigma, stated_uncertainty

__all__ = ["InversionResult", "TwoBandProblem", "BandData", "refl_factor", "fit_parametric", "fisher_information", "cramer_rao",
           "truth_theta", "Coverage", "coverage", "pooled", "converge_quadrature", "render_noise_sigma", "stated_uncertainty", "PARAMS", "BOUNDS", "TexelGrid", "texel_grid", "texel_operator", "texel_index", "fit_inverse",
           "texel_start", "texel_truth", "choose_smoothness", "TexelOperator", "apparent_field", "AD_PARAMS", "ad_misfit", "fpa_psf", "fit_deconvolve",
           "METHODS", "RetrievalOptions", "ParametricFit", "InverseFit", "DeconvolutionFit", "profile_model", "hit_temperatures", "run"]
