"""Coverage of a retrieval's stated uncertainty: how often the stated 1-sigma (2-sigma) holds the error.

:func:`coverage` draws N noisy frame pairs of one render pair (seeded), retrieves each, and compares the error
against the truth (the scene's ``gaussian_hotspot``) with the 1-sigma the retrieval states beside its answer.  An
honest uncertainty covers the error 68 % (95 %) of the time and mean |error| / sigma is sqrt(2 / pi) = 0.80.

What the draws vary is the camera noise; the render (its Monte Carlo noise) is the same for all N, so its term
enters as one fixed offset per render: pool :class:`Coverage` over several renders (:func:`pooled`) for a statement
about that term too.  Units: K.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mitsuba_ir.analysis.inversion.parametric import fit_parametric, truth_theta
from mitsuba_ir.analysis.inversion.problem import TwoBandProblem
from mitsuba_ir.analysis.inversion.texels import choose_smoothness, fit_inverse, texel_grid, texel_operator
from mitsuba_ir.analysis.inversion.uncertainty import TERMS, converge_quadrature, stated_uncertainty
from mitsuba_ir.config.readout import preset

COVERAGE_METHODS = ("parametric", "inverse")


@dataclass
class Coverage:
    """N retrievals of one case: per draw the seed, peak estimate, stated 1-sigma and error [K] (and, for the
    parametric method, the stated terms); ``truth_k`` the true peak; ``label`` what the case is."""

    method: str
    truth_k: float
    seeds: np.ndarray
    peak_k: np.ndarray
    sigma_k: np.ndarray
    terms_k: dict = field(default_factory=dict)  # {term: (N,)} (parametric)
    label: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def error_k(self) -> np.ndarray:
        return self.peak_k - self.truth_k

    @property
    def z(self) -> np.ndarray:
        return self.error_k / self.sigma_k

    def within(self, k: float) -> float:
        """Fraction of the draws whose |error| <= k x the stated sigma.

        Parameters
        ----------
        k : float
            Multiple of the stated sigma [1].

        Returns
        -------
        float
            The fraction [1].
        """
        return float(np.mean(np.abs(self.z) <= k))

    def summary(self) -> dict:
        """The coverage's JSON-ready summary: the case, the draws' count, the fractions within 1 and 2 sigma, mean |z|,
        the mean stated sigma [K] and the RMS error [K].

        Returns
        -------
        dict
        """
        e = self.error_k
        out = {"label": self.label, "method": self.method, "draws": int(len(e)), "truth_peak_k": self.truth_k,
               "mean_error_k": float(np.mean(e)), "scatter_k": float(np.std(e, ddof=1)) if len(e) > 1 else 0.0,
               "mean_stated_sigma_k": float(np.mean(self.sigma_k)), "mean_abs_error_over_sigma": float(np.mean(np.abs(self.z))),
               "within_1_sigma": self.within(1.0), "within_2_sigma": self.within(2.0)}
        if self.terms_k:
            out["mean_terms_k"] = {t: float(np.mean(v)) for t, v in self.terms_k.items()}
        out.update({k: v for k, v in self.extra.items() if k != "parts"})
        return out

    def quadrature_converged(self) -> bool:
        """Whether every render's quadrature converged (parametric; True for the inverse method).

        Returns
        -------
        bool
        """
        return all(p.get("quadrature_converged", True) for p in self.extra.get("parts", [self.extra]))


def pooled(results: list, label: str = "pooled") -> Coverage:
    """One :class:`Coverage` of several cases' draws (errors and sigmas side by side; truth 0, peaks the errors).

    Parameters
    ----------
    results : list of Coverage
        The cases.
    label : str
        The pooled case's name.

    Returns
    -------
    Coverage
    """
    terms = {t: np.concatenate([r.terms_k[t] for r in results]) for t in TERMS} if all(r.terms_k for r in results) else {}
    return Coverage(results[0].method, 0.0, np.concatenate([r.seeds for r in results]),
                    np.concatenate([r.error_k for r in results]), np.concatenate([r.sigma_k for r in results]), terms,
                    label, {"parts": [p for r in results for p in r.extra.get("parts", [r.extra])]})


def coverage(mwir_image, lwir_image, n: int, integration_time_s: float, method: str = "parametric", seed: int = 1000,
             scenario=None, scene_xmls=None, label: str = "", progress=None, presets: tuple | None = None) -> Coverage:
    # size: the case (two renders, the frames' integration time), the draws and the options of a retrieval
    """Retrieve the hot spot from ``n`` seeded noisy frame pairs (seeds ``seed``, ``seed`` + 2, ...; each pair is
    (s, s + 1)) of one render pair with ``method`` (COVERAGE_METHODS) and collect error and stated 1-sigma.  The
    parametric method's quadrature is converged on the first draw and kept; the inverse method's smoothness is chosen
    by the evidence on the first draw and kept.  ``progress(i, n)`` after each draw.

    Parameters
    ----------
    mwir_image, lwir_image : SpectralImage
        The renders.
    n : int
        Draws [1].
    integration_time_s : float
        [s].
    method : str
        A name of COVERAGE_METHODS.
    seed : int
        The first seed.
    scenario : Scenario, optional
        The scenario.
    scene_xmls : tuple of path-like, optional
        The renders' scenes.
    label : str
        The case's name.
    progress : callable, optional
        ``progress(advance, description)``.
    presets : tuple of str, optional
        (MWIR, LWIR) real arrays' camera presets: every draw a different camera of that make (its fixed pattern's
        seed ``fpn_seed`` + the draw), its frames in codes after its NUC (the stated 1-sigma's claim is over the
        arrays a maker builds, not over the frames of one).

    Returns
    -------
    Coverage
    """
    if method not in COVERAGE_METHODS:
        raise ValueError(f"coverage: method must be one of {COVERAGE_METHODS}, got {method!r}")
    if int(n) < 2:
        raise ValueError(f"coverage needs at least 2 draws, got {n}")
    readouts = tuple(preset(name) for name in presets) if presets else None
    P = TwoBandProblem.from_images(mwir_image, lwir_image, integration_time_s, seed, True, scenario,
                                   scene_xmls=scene_xmls, readouts=readouts)
    if P.bands[0].geometry.spot_truth is None:
        raise ValueError("coverage needs the truth: the renders' temperature must be a gaussian_hotspot")
    truth = float(truth_theta(P)[0])
    seeds, peaks, sigmas, terms, extra = [], [], [], {t: [] for t in TERMS}, {}
    if method == "parametric":
        P, fit0, quad = converge_quadrature(P, fit_parametric(P))
        extra = {"n_sub": quad["n_sub"], "quadrature_converged": quad["converged"]}
    else:
        grid = texel_grid(P)
        ops = texel_operator(P, grid)  # the geometry's: the same for every draw
        fit0 = choose_smoothness(P, grid=grid, ops=ops)
        extra = {"smoothness_k": float(fit0.smoothness_k)}
    for i in range(int(n)):
        s = seed + 2 * i
        Q = P if i == 0 else P.redraw(s, scenario, fpn_seed_offset=i if readouts else 0)
        if method == "parametric":
            f = fit0 if i == 0 else fit_parametric(Q, x0=fit0.x)
            u = stated_uncertainty(Q, f, quad)
            peaks.append(f.theta["peak_temperature_k"])
            sigmas.append(u["total"]["peak_temperature_k"])
            for t in TERMS:
                terms[t].append(u["terms"][t]["peak_temperature_k"])
        else:
            f = fit0 if i == 0 else fit_inverse(Q, smoothness_k=fit0.smoothness_k, grid=grid, ops=ops)
            peaks.append(f.peak_temperature_k)
            sigmas.append(f.peak_sigma_k)
        seeds.append(s)
        if progress is not None:
            progress(i + 1, int(n))
    sig = np.asarray(sigmas, float)
    if not np.all(np.isfinite(sig) & (sig > 0)):
        raise ValueError(f"coverage: a stated sigma is not finite and > 0 ({sig})")
    return Coverage(method, truth, np.asarray(seeds), np.asarray(peaks, float), sig,
                    {t: np.asarray(v, float) for t, v in terms.items()} if method == "parametric" else {},
                    label, extra)


def expected_mean_abs_z() -> float:
    """E|z| for z ~ N(0, 1): sqrt(2 / pi).

    Returns
    -------
    float
        [1].
    """
    return math.sqrt(2.0 / math.pi)
