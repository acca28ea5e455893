"""Hot-spot temperature retrieval from the two-band FPA signals: the thesis' estimators (section 4.3).

The forward model of one FPA pixel filled by a uniform grey body (thesis eqs. 3.17, 3.32, 4.4)::

    S_b(T, eps) = tau_int sum_k c_k [ a_k eps B(lambda_k, T) + P_k ]                          [electrons]
    c_k = tau_opt tau_filter (A_eff / s_img^2) eta(lambda_k) (lambda_k / h c) w_det^2 dlambda_k

with the bins of the render (wavelengths, widths from the spectral EXR header), B per nm, and the atmosphere
according to the thesis' cases (section 4.3.3): **case 1** a blackbody with no atmosphere (a_k = 1, P_k = 0);
**case 2** the atmospheric transmission known (a_k = tau_atm,k); **case 3** also the observer-to-target path
radiance known (P_k = L_path,k).  These are exactly the camera's own weights
(:func:`mitsuba_ir.camera.pipeline.fpa_signal_fast`), so a uniform field is recovered exactly.

Estimators (per pixel):

* :func:`fit_thesis` -- the two-band least-squares fit of T_eff and eps' (eq. 4.4; the thesis' "total
  reflectivity" rho' = 1 - eps'): two bands, two unknowns, solved exactly through the band ratio (which
  eliminates eps') when a solution with 0 <= eps' <= 1 exists, else by bounded least squares on relative
  residuals.  The ideal radiometric case (section 4.3.1: T = 567 K, eps = 0.74) is recovered exactly.
* :func:`apparent_temperature` -- eps = 1 in one band (a root of S_b(T, 1) = S) or in both bands (least squares),
  for the three cases (figs. 4.14-4.16).

Units: temperatures K, signals electrons per FPA pixel, wavelengths m.
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import brentq, least_squares

from mitsuba_ir.camera.model import CameraModel, SaturationWarning
from mitsuba_ir.camera.pipeline import fpa_sum, run_camera
from mitsuba_ir.camera.pixels import film_to_fpa
from mitsuba_ir.camera.radiometric import converted_frame
from mitsuba_ir.config.readout import real_camera
from mitsuba_ir.config.scenario import BAND_DETECTOR, DEFAULT, RETRIEVAL_INTEGRATION_TIME_S
from mitsuba_ir.physics.hotspot import hotspot_temperature
from mitsuba_ir.physics.radiometry import planck
from mitsuba_ir.scene import shipped
from mitsuba_ir.scene.info import SceneError, read_defaults

CASES = (1, 2, 3)
T_RANGE_K = (50.0, 5000.0)


@dataclass(frozen=True)
class BandModel:
    """Per-bin weights of one band's forward model (see the module docstring).

    c: (K,) electrons per (W/(m^2 sr nm)) per s; lam_m: (K,) bin centres; tau_atm, path: (K,) the header's
    transmission and observer-to-target path radiance [W/(m^2 sr nm)]; integration_time_s: integration time [s]."""

    band: str
    lam_m: np.ndarray
    c: np.ndarray
    tau_atm: np.ndarray
    path: np.ndarray
    integration_time_s: float

    @classmethod
    def from_image(cls, image, detector, integration_time_s: float, scenario=None) -> BandModel:
        """The weights for a rendered spectral EXR (:class:`mitsuba_ir.io.spectral_exr.SpectralImage`) and a
        detector name or :class:`~mitsuba_ir.camera.detectors.Detector`, as the camera would apply them.

        Parameters
        ----------
        image : SpectralImage
            The render.
        detector : str or Detector
            The detector.
        integration_time_s : float
            Integration time [s].
        scenario : Scenario, optional
            The scenario.

        Returns
        -------
        BandModel
        """
        h = image.header
        for name in ("tau_atm", "path_radiance_target"):
            if getattr(h, name) is None:
                raise ValueError(f"spectral EXR lacks the header attribute {h.attribute(name)}; render it with "
                                 "mitsuba-ir render")
        cam = CameraModel.for_header(h, detector, integration_time_s, scenario)
        lam = np.asarray(image.wavelength_m, float)
        os_ = round(h.oversampling)
        geo = cam.image_gain(lam)
        w = cam.electron_rate(lam, h.bin_widths_nm, h.image_plane_pixel_m) * os_**2  # per FPA pixel
        return cls(h.band or "", lam, geo * w, np.asarray(h.tau_atm, float), np.asarray(h.path_radiance_target, float),
                   float(integration_time_s))

    def _terms(self, case: int):
        if case not in CASES:
            raise ValueError(f"case must be one of {CASES} (thesis section 4.3.3), got {case!r}")
        a = np.ones_like(self.c) if case == 1 else self.tau_atm
        p = np.zeros_like(self.c) if case < 3 else self.path
        return a, p

    def emission(self, temperature_k, case: int = 3):
        """tau_int sum_k c_k a_k B_k(T) [electrons] (eps = 1, no path term); broadcasts over T.

        Parameters
        ----------
        temperature_k : float or ndarray
            [K].
        case : int
            The estimator's case.

        Returns
        -------
        ndarray
            [e-].
        """
        a, _ = self._terms(case)
        t = np.asarray(temperature_k, float)
        B = planck(self.lam_m[:, None], t.ravel()[None, :]) * 1e-9  # W/(m^2 sr nm)
        return (self.integration_time_s * (self.c * a) @ B).reshape(t.shape)

    def offset(self, case: int = 3) -> float:
        """tau_int sum_k c_k P_k [electrons] (the path radiance's signal).

        Parameters
        ----------
        case : int
            The estimator's case.

        Returns
        -------
        float
            [e-].
        """
        _, p = self._terms(case)
        return float(self.integration_time_s * np.sum(self.c * p))

    def signal(self, temperature_k, emissivity=1.0, case: int = 3):
        """S_b(T, eps) [electrons per FPA pixel].

        Parameters
        ----------
        temperature_k : float or ndarray
            [K].
        emissivity : float or ndarray
            [1].
        case : int
            The estimator's case.

        Returns
        -------
        ndarray
            [e-].
        """
        return np.asarray(emissivity, float) * self.emission(temperature_k, case) + self.offset(case)


def _solve_t(f, target: float) -> float:
    """T in T_RANGE_K with f(T) = target (f increasing); NaN if outside."""
    lo, hi = T_RANGE_K
    flo, fhi = f(lo) - target, f(hi) - target
    if not (np.isfinite(flo) and np.isfinite(fhi)) or flo > 0 or fhi < 0:
        return float("nan")
    return float(brentq(lambda t: f(t) - target, lo, hi, xtol=1e-10, rtol=1e-14))


def fit_bounded(s1, s2, m_mwir: BandModel, m_lwir: BandModel, case: int = 3, n_grid: int = 2048):
    """Bounded least squares of the relative residuals S_b(T, eps)/s_b - 1 over T in T_RANGE_K [K], eps' in [0, 1],
    vectorised over pixels (1-D arrays ``s1``, ``s2`` [electrons]).

    The residuals are linear in eps', so for each T the optimal eps' is closed form (clipped to [0, 1]); T minimises
    that profile: a search on ``n_grid`` log-spaced temperatures shared by every pixel, then 80 golden-section steps
    between the best node's neighbours (the bracket shrinks to 1e-16 of itself).  Global to within the grid's
    resolution, where a local solver started at (500 K, 0.5) may stop in another basin.  Returns (T, eps').

    Parameters
    ----------
    s1, s2 : ndarray
        Signals [e-].
    m_mwir, m_lwir : BandModel
        The bands.
    case : int
        The estimator's case.
    n_grid : int
        Temperature grid [1].

    Returns
    -------
    t : ndarray
        [K].
    e : ndarray
        [1].
    """
    s1 = np.asarray(s1, float)
    s2 = np.asarray(s2, float)
    o1, o2 = m_mwir.offset(case), m_lwir.offset(case)

    def profile(e1, e2, a, b):
        u1, u2, v1, v2 = e1 / a, e2 / b, o1 / a - 1.0, o2 / b - 1.0
        den = u1 * u1 + u2 * u2
        e = np.clip(-(u1 * v1 + u2 * v2) / np.where(den > 0, den, 1.0), 0.0, 1.0)
        return (e * u1 + v1) ** 2 + (e * u2 + v2) ** 2, e

    g = np.geomspace(T_RANGE_K[0], T_RANGE_K[1], n_grid)
    E1, E2 = m_mwir.emission(g, case), m_lwir.emission(g, case)
    k = np.empty(s1.shape, int)
    for j in range(0, s1.size, 256):  # 256 pixels x n_grid at a time
        c, _ = profile(E1[None, :], E2[None, :], s1[j:j + 256, None], s2[j:j + 256, None])
        k[j:j + 256] = np.argmin(c, axis=1)
    lo = np.log(g[np.maximum(k - 1, 0)])
    hi = np.log(g[np.minimum(k + 1, n_grid - 1)])
    r = (math.sqrt(5.0) - 1.0) / 2.0

    def cost(x):
        t = np.exp(x)
        return profile(m_mwir.emission(t, case), m_lwir.emission(t, case), s1, s2)[0]

    x1, x2 = hi - r * (hi - lo), lo + r * (hi - lo)
    f1, f2 = cost(x1), cost(x2)
    for _ in range(80):
        left = f1 <= f2  # the minimum lies in [lo, x2], else in [x1, hi]
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        nx1 = np.where(left, hi - r * (hi - lo), x2)
        nx2 = np.where(left, x1, lo + r * (hi - lo))
        fe = cost(np.where(left, nx1, nx2))  # the one new point of each bracket
        f1, f2 = np.where(left, fe, f2), np.where(left, f1, fe)
        x1, x2 = nx1, nx2
    t = np.exp(0.5 * (lo + hi))
    _, e = profile(m_mwir.emission(t, case), m_lwir.emission(t, case), s1, s2)
    return t, e


def fit_thesis(s_mwir, s_lwir, m_mwir: BandModel, m_lwir: BandModel, case: int = 3):
    """Two-band least-squares estimate (T_eff [K], eps') per pixel (thesis section 4.3, eq. 4.4).

    Exact where the band ratio admits 0 <= eps' <= 1; elsewhere the bounded least-squares optimum of the
    relative residuals (T in T_RANGE_K, eps' in [0, 1]).  Returns arrays shaped like the inputs.

    Parameters
    ----------
    s_mwir, s_lwir : ndarray
        Signals [e-].
    m_mwir, m_lwir : BandModel
        The bands.
    case : int
        The estimator's case.

    Returns
    -------
    t_eff : ndarray
        [K].
    eps : ndarray
        [1].
    """
    b1, b2 = np.broadcast_arrays(np.asarray(s_mwir, float), np.asarray(s_lwir, float))
    shape = b1.shape
    s1, s2 = b1.ravel(), b2.ravel()
    T = np.full(s1.shape, np.nan)
    E = np.full(s1.shape, np.nan)
    o1, o2 = m_mwir.offset(case), m_lwir.offset(case)
    rest = []
    for idx in range(s1.size):
        a, b = s1[idx] - o1, s2[idx] - o2
        t = float("nan")
        if a > 0 and b > 0:  # ratio A_mw(T)/A_lw(T) increases with T
            t = _solve_t(lambda x: math.log(m_mwir.emission(x, case) / m_lwir.emission(x, case)), math.log(a / b))
        e = a / float(m_mwir.emission(t, case)) if np.isfinite(t) else float("nan")
        if np.isfinite(t) and 1.0 < e <= 1.0 + 1e-9:  # a blackbody, up to rounding
            e = 1.0
        if np.isfinite(t) and 0.0 <= e <= 1.0:
            T[idx], E[idx] = t, e
        else:
            rest.append(idx)
    if rest:  # no exact solution: the bounded least-squares optimum, all such pixels at once
        sel = np.array(rest)
        T[sel], E[sel] = fit_bounded(s1[sel], s2[sel], m_mwir, m_lwir, case)
    return T.reshape(shape), E.reshape(shape)


def apparent_temperature(signal, model: BandModel | tuple, case: int = 1):
    """Apparent (eps = 1) temperature [K] per pixel: one band (a root), or two bands (``model`` and ``signal`` a
    pair: least squares of the relative residuals over T) -- the thesis' figs. 4.14-4.16.

    Parameters
    ----------
    signal : ndarray or tuple of ndarray
        Signal(s) [e-].
    model : BandModel or tuple
        The band(s).
    case : int
        The estimator's case.

    Returns
    -------
    ndarray
        [K].
    """
    if isinstance(model, tuple):
        (m1, m2), (s1, s2) = model, signal
        s1, s2 = np.broadcast_arrays(np.asarray(s1, float), np.asarray(s2, float))
        out = np.full(s1.shape, np.nan)
        for idx in np.ndindex(s1.shape):
            sol = least_squares(lambda p: [m1.signal(p[0], 1.0, case) / s1[idx] - 1,
                                           m2.signal(p[0], 1.0, case) / s2[idx] - 1],
                                x0=[500.0], bounds=([T_RANGE_K[0]], [T_RANGE_K[1]]), x_scale=[100.0], xtol=1e-12)
            out[idx] = sol.x[0]
        return out
    s = np.asarray(signal, float)
    off = model.offset(case)
    return np.vectorize(lambda v: _solve_t(lambda t: float(model.emission(t, case)), v - off))(s)


# --------------------------------------------------------------------------- profiles on simulated data
def axis_profile(image, alignment: str = "edge_center", z_range_m=(-1.5, 3.5), scenario=None,
                 body_separation_m: float | None = None) -> dict:
    """FPA pixels along the missile axis line through the spot centre (z = 0) towards the body point, and the
    true temperature there (gaussian_hotspot on the side wall facing the observer: T(z) = T_body +
    (T_peak - T_body) exp(-z^2 / (2 sigma^2))).  Needs the named film positions in the EXR header.

    ``body_separation_m``: spot centre to body point [m] (default: the scenario's; for the thesis' flat target
    plane, a ``*_flat.xml`` render, its ``thesis_body_separation_m``).

    Returns {"rows", "cols": FPA indices, "z_m": axial position of the pixel's axis point, "truth_k"}.

    Parameters
    ----------
    image : SpectralImage
        The render.
    alignment : str
        The FPA grid's alignment.
    z_range_m : tuple of float
        [m].
    scenario : Scenario, optional
        The scenario.
    body_separation_m : float, optional
        [m].

    Returns
    -------
    dict
        ``rows``, ``cols``, ``z_m`` [m], ``truth_k`` [K].
    """
    sc = scenario or DEFAULT
    hdr = image.header
    if hdr.hotspot_film_px is None or hdr.body_film_px is None:
        raise ValueError("axis_profile needs mitsubaIR.hotspotFilm_px and bodyFilm_px (render with mitsuba-ir render)")
    h = np.asarray(hdr.hotspot_film_px, float)
    b = np.asarray(hdr.body_film_px, float)
    os_ = hdr.oversampling
    if body_separation_m is None:
        flat = str(hdr.scene or "").endswith("_flat.xml")
        body_separation_m = sc.thesis_body_separation_m if flat else sc.body_separation_m
    seen = {}
    for z in np.linspace(z_range_m[0], z_range_m[1], 2001):
        x, y = h + (b - h) * (z / body_separation_m)
        rc = film_to_fpa(float(x), float(y), os_, alignment)
        seen.setdefault(rc, []).append(z)
    rows, cols, zs = [], [], []
    for (r, c), zz in seen.items():
        rows.append(r)
        cols.append(c)
        zs.append(float(np.mean(zz)))
    order = np.argsort(zs)
    z = np.asarray(zs)[order]
    spot = render_spot(hdr, sc)
    truth = hotspot_temperature(z**2, spot["peak_temperature_k"], spot["body_temperature_k"], spot["sigma_m"])
    return {"rows": np.asarray(rows)[order], "cols": np.asarray(cols)[order], "z_m": z, "truth_k": truth}


def render_spot(hdr, scenario=None) -> dict:
    """The hot spot a render was made with: its scene's ``<default>`` values (the shipped scene its header names,
    where it is one) under the render's recorded ``-D`` values; the scenario's where neither says. {peak_temperature_k,
    body_temperature_k, sigma_m, source}.

    Parameters
    ----------
    hdr : RenderHeader
        The render's header.
    scenario : Scenario, optional
        The scenario.

    Returns
    -------
    dict
        Temperatures [K], sigma [m].
    """
    sc = scenario or DEFAULT
    vals, src = {}, "scenario"
    name = Path(str(hdr.scene or "")).stem
    if name in shipped.names():
        try:
            vals.update(read_defaults(shipped.path(f"{name}.xml")))
            src = f"scene {name}.xml"
        except SceneError:
            pass
    d = hdr.defines_dict
    if any(k in d for k in ("peak_temperature", "body_temperature", "sigma")):
        src += " + the render's -D"
    vals.update(d)

    def num(key, default):
        try:
            return float(vals[key]) if key in vals else float(default)
        except ValueError:
            return float(default)

    return {"peak_temperature_k": num("peak_temperature", sc.peak_temperature_k),
            "body_temperature_k": num("body_temperature", sc.body_temperature_k),
            "sigma_m": num("sigma", sc.hotspot_sigma_m), "source": src}


@dataclass
class ThesisRetrieval:
    """The thesis' estimator along the missile's axis (:func:`retrieve`): per FPA pixel of the axis (``rows``,
    ``cols``; ``z_m`` [m] from the spot centre) the truth [K] (None without one), T_eff [K] and eps' of eq. 4.4, the
    apparent temperatures [K] by (case, band) and ``at_search_bound``; ``summary``: the numbers summary.json holds."""

    z_m: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    truth_k: np.ndarray | None
    t_eff_k: np.ndarray
    eps: np.ndarray
    apparent: dict
    summary: dict
    at_search_bound: np.ndarray


def _band_frame(image, detector: str, integration_time_s: float, seed: int, scenario, preset_name: str | None):
    """One band's frame for the thesis' estimator [e-], the pixels it cannot use, and the band's scenario: the ideal
    array's camera frame (saturated pixels unusable), or a real array's (``preset_name``: a camera preset with a NUC)
    raw codes through its NUC in floating point and converted back to photo-electrons by its radiometric calibration
    (:func:`~mitsuba_ir.camera.radiometric.converted_frame`; the mean dark charge added back, as the ideal frame
    holds it), its bad, defective and saturated pixels unusable. Returns (the camera's result, the frame, the
    unusable pixels, the band's scenario, the :class:`~mitsuba_ir.camera.radiometric.ConvertedFrame` or None)."""
    if preset_name is None:
        cam = run_camera(image, detector, integration_time_s, seed=seed, scenario=scenario)
        sat = cam.saturated if cam.saturated is not None else np.zeros(cam.frame.shape, bool)
        return cam, cam.frame, np.asarray(sat, bool), scenario, None
    p = real_camera(preset_name)
    sc = dataclasses.replace(scenario or DEFAULT, **p.scenario)
    cam = run_camera(image, detector, integration_time_s, seed=seed, scenario=sc, readout=p.readout,
                     output_level="dn")
    model = CameraModel.for_image(image, detector, integration_time_s, sc, readout=p.readout)
    conv = converted_frame(cam, model, image.header.band_m, seed)
    dark = cam.header.dark_current_e_s * integration_time_s
    return cam, conv.electrons + dark, ~conv.usable, sc, conv


def retrieve(mwir_image, lwir_image, integration_time_s: float = RETRIEVAL_INTEGRATION_TIME_S, case: int = 3, seed: int = 0,
             noisy: bool = True, scenario=None, presets: tuple | None = None) -> dict:
    # size: the two renders, the estimator's case and frames, and the cameras
    """The thesis' estimators along the missile axis of two rendered bands: simulate the camera (InSb MWIR,
    HgCdTe LWIR; the seeded noisy frame, or the noise-free signal), then per axis pixel the two-band (T_eff,
    eps') fit of ``case`` and the apparent temperatures of cases 1-3 (MWIR, LWIR, two-band).

    Returns {"z_m", "truth_k", "rows", "cols", "t_eff_k", "eps", "apparent": {(case, which): K}, "summary"}.

    Parameters
    ----------
    mwir_image, lwir_image : SpectralImage
        The renders.
    integration_time_s : float
        [s].
    case : int
        The estimator's case.
    seed : int
        The frames' seed.
    noisy : bool
        Noisy frames.
    scenario : Scenario, optional
        The scenario.
    presets : tuple of str, optional
        (MWIR, LWIR) real arrays' camera presets (each with a NUC): the estimator on their codes after the NUC,
        converted back to electrons (:func:`_band_frame`); their bad and defective pixels dropped like saturated
        ones. None: the thesis' ideal arrays.

    Returns
    -------
    ThesisRetrieval
    """
    d_m, d_l = BAND_DETECTOR["mwir"], BAND_DETECTOR["lwir"]
    if presets is not None and not noisy:
        raise ValueError("a real array's retrieval simulates its own noisy frames in codes: no noise-free frames")
    names = tuple(presets) if presets is not None else (None, None)
    with warnings.catch_warnings():  # saturated pixels are dropped and counted below (summary, the CLI's warning)
        warnings.simplefilter("ignore", SaturationWarning)
        (cm, f1, bad1, sc1, _), (cl, f2, bad2, sc2, _) = (
            _band_frame(img, det, integration_time_s, sd, scenario, name)
            for img, det, sd, name in ((mwir_image, d_m, seed, names[0]), (lwir_image, d_l, seed + 1, names[1])))
    mm = BandModel.from_image(mwir_image, d_m, integration_time_s, sc1)
    ml = BandModel.from_image(lwir_image, d_l, integration_time_s, sc2)
    prof = axis_profile(mwir_image, scenario=scenario)
    if not np.array_equal(prof["rows"], axis_profile(lwir_image, scenario=scenario)["rows"]):
        raise ValueError("the two renders' named points land on different FPA pixels: render both bands of one scene")
    r, c = prof["rows"], prof["cols"]
    s1 = np.maximum((f1 if noisy else cm.signal_e)[r, c], 1.0)
    s2 = np.maximum((f2 if noisy else cl.signal_e)[r, c], 1.0)
    # a pixel at the full well in either band says nothing of its temperature but "at least": dropped (NaN in the
    # profile, an empty CSV cell), counted in the summary; so is a real array's bad or defective pixel
    sat = bad1[r, c] | bad2[r, c]
    i0 = int(np.argmin(np.abs(prof["z_m"])))
    if sat[i0]:
        raise ValueError(f"the peak pixel ({int(r[i0])}, {int(c[i0])}) reaches the full well at integration time "
                         f"{integration_time_s:g} s (or is a real array's bad pixel): its temperature cannot be "
                         "retrieved; use a shorter integration time")
    T, E = fit_thesis(s1, s2, mm, ml, case)
    T, E = np.where(sat, np.nan, T), np.where(sat, np.nan, E)
    at_bound = ~sat & ((T <= T_RANGE_K[0] * (1 + 1e-6)) | (T >= T_RANGE_K[1] * (1 - 1e-6)))
    app = {}
    for k in CASES:
        app[(k, "mwir")] = np.where(sat, np.nan, apparent_temperature(s1, mm, k))
        app[(k, "lwir")] = np.where(sat, np.nan, apparent_temperature(s2, ml, k))
        app[(k, "two-band")] = np.where(sat, np.nan, apparent_temperature((s1, s2), (mm, ml), k))
    summary = _thesis_summary(case, integration_time_s, noisy, seed, r, c, i0, T, E, prof, app, sat, at_bound)
    summary["cameras"] = ",".join(presets) if presets is not None else "ideal"
    return ThesisRetrieval(prof["z_m"], prof["rows"], prof["cols"], prof["truth_k"], T, E, app, summary, at_bound)


def _thesis_summary(case, integration_time_s, noisy, seed, r, c, i0, T, E, prof, app, sat, at_bound) -> dict:
    # size: the thesis estimator's summary: one argument per quantity it reports
    """summary.json of :func:`retrieve`: every value finite or None (the search bounds and dropped pixels said)."""
    ok = np.isfinite(T)
    return {"method": f"thesis two-band least squares (eq. 4.4), case {case}",
            "integration_time_s": integration_time_s, "noise": "seeded noisy frame" if noisy else "none",
            "seed": seed, "peak_pixel_rc": [int(r[i0]), int(c[i0])],
            "peak_temperature_k": float(T[i0]), "true_temperature_at_peak_pixel_k": float(prof["truth_k"][i0]),
            "emissivity_at_peak": float(E[i0]),
            "rms_error_along_axis_k": float(np.sqrt(np.mean((T[ok] - prof["truth_k"][ok]) ** 2))) if ok.any()
            else None,
            "apparent_peak_k": {f"case{k}_{w}": (float(np.nanmax(v)) if np.isfinite(v).any() else None)
                                for (k, w), v in app.items()},
            "peak_temperature_uncertainty_k": None,
            "axis_pixels": int(r.size), "saturated_pixels_dropped": int(sat.sum()),
            "search_bounds_k": list(T_RANGE_K), "pixels_at_search_bound": int(at_bound.sum()),
            "peak_at_search_bound": bool(at_bound[i0])}


def unblurred_signal(image, model: BandModel) -> np.ndarray:
    """Diagnostic: the FPA signal [electrons] the camera would record without any blur (optics, turbulence):
    the render's radiance summed over each FPA pixel with the band model's weights.  The thesis' estimator
    applied to it isolates what the point spread function does to the retrieval.

    Parameters
    ----------
    image : SpectralImage
        The render.
    model : BandModel
        The band.

    Returns
    -------
    ndarray
        [e-].
    """
    os_ = round(image.header.oversampling)
    rate = np.tensordot(model.c / os_**2, np.asarray(image.radiance, np.float64), axes=1)
    return model.integration_time_s * fpa_sum(rate, os_)
