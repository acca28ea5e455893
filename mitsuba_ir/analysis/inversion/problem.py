"""The two-band retrieval problem: the data (camera frames), the forward model of each band and the noise
weights (see :mod:`mitsuba_ir.analysis.inversion`)."""
from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, least_squares

from mitsuba_ir.analysis.forward import CameraOperator, TargetGeometry, reflected_on_crop, window_slices
from mitsuba_ir.analysis.inversion.spots import GAUSSIAN, GAUSSIAN_PARAMS, SpotLaw
from mitsuba_ir.analysis.retrieval import BandModel
from mitsuba_ir.camera.model import CameraModel
from mitsuba_ir.camera.pipeline import fpa_sum, run_camera
from mitsuba_ir.camera.radiometric import RadiometricCalibration, converted_frame
from mitsuba_ir.config.readout import CameraPreset
from mitsuba_ir.config.scenario import BAND_DETECTOR, DEFAULT, RETRIEVAL_INTEGRATION_TIME_S

PARAMS = GAUSSIAN_PARAMS


def refl_factor(eps: float, eps0: float) -> float:
    """Reflectance relative to the scene's: (1 - eps) / (1 - eps0); 0 for a black scene material (no lobe).

    Parameters
    ----------
    eps, eps0 : float
        The emissivity and the scene's [1].

    Returns
    -------
    float
        [1].
    """
    return (1.0 - eps) / (1.0 - eps0) if eps0 < 1.0 else 0.0


@dataclass
class BandData:
    """One band's measured window and its model pieces (see the module docstring)."""

    band: str
    image: object
    geometry: TargetGeometry
    op: CameraOperator
    data: np.ndarray  # measured electrons (frame - mean dark charge), window
    var: np.ndarray  # noise variance [e-^2], window
    mask: np.ndarray  # pixels used (not saturated)
    s_const: np.ndarray  # background + path-radiance excess [e-], window
    s_refl: np.ndarray  # reflected environment at the scene's reflectance [e-], window
    signal_true: np.ndarray  # the camera's noise-free signal (for diagnostics and the CRB), window
    tau_scale: float = 1.0  # the estimator's assumed tau_atm / the true one (sensitivity studies)
    # a real array's radiometric calibration (its codes -> electrons; None: the ideal array's electrons)
    radiometric: RadiometricCalibration | None = None

    def model(self, t_hits, eps: float, eps0: float) -> np.ndarray:
        """Electrons in the window for per-hit temperatures [K] and emissivity eps.

        Parameters
        ----------
        t_hits : ndarray
            Per-hit temperatures [K].
        eps : float
            Emissivity [1].
        eps0 : float
            The scene's [1].

        Returns
        -------
        ndarray
            Window signal [e-].
        """
        e = self.op(self.geometry.emission(t_hits))
        return self.s_const + self.tau_scale * ((eps / eps0) * e + refl_factor(eps, eps0) * self.s_refl)


def band_frames(image, detector, integration_time_s: float, seed: int, scenario, op: CameraOperator,
                readout: CameraPreset | None = None, noisy: bool = True, frame=None) -> dict:
    # size: one band's camera set-up (render, detector, time, seed, scenario, operator, readout) and the frame's kind
    """One band's measured window: the camera's frame on the operator's window less the mean dark charge, its
    noise variance and the pixels to use. The ideal array: the camera's noisy frame in electrons (or its noise-free
    signal, or a given ``frame`` [e-] on the full FPA). A real array (``readout``, a camera preset with a NUC): its
    raw codes with the NUC applied in floating point (as radiometric software treats a science camera's raw counts;
    :mod:`mitsuba_ir.camera.radiometric` on why not its rounded output), converted to photo-electrons by the
    array's radiometric calibration
    (:func:`~mitsuba_ir.camera.radiometric.radiometric_calibration`: the NUC's views and a check view), the variance
    the conversion leaves (residual fixed pattern, the calibration's noise, quantisation) added to the temporal
    noise, its bad and defective pixels left out.

    Parameters
    ----------
    image : SpectralImage
        The render.
    detector : str
        The detector.
    integration_time_s : float
        [s].
    seed : int
        The frame's seed (and the calibration's).
    scenario : Scenario
        The band's scenario (a preset's fields applied).
    op : CameraOperator
        The band's operator (its window and noise model).
    readout : CameraPreset, optional
        A real array's preset (its readout with a NUC).
    noisy : bool
        Noisy frames (else the noise-free signal; the ideal array only).
    frame : ndarray, optional
        A given frame [e-] (the ideal array only).

    Returns
    -------
    dict
        ``camera`` (the CameraResult), ``data`` [e-], ``var`` [e-^2], ``mask`` (bool), ``radiometric``
        (RadiometricCalibration or None), on the window.
    """
    rs, cs = window_slices(op)
    if readout is None:
        cam = run_camera(image, detector, integration_time_s, seed=seed, scenario=scenario)
        dark = cam.header.dark_current_e_s * integration_time_s
        raw = np.asarray(frame, float) if frame is not None else (cam.frame if noisy else cam.signal_e + dark)
        d = raw[rs, cs] - dark
        var = op.model.noise(np.maximum(d, 0.0))["total"] ** 2
        return {"camera": cam, "data": d, "var": var, "mask": np.isfinite(d) & ~cam.saturated[rs, cs],
                "radiometric": None}
    if frame is not None or not noisy:
        raise ValueError("a real array's retrieval simulates its own noisy frames in codes: no given or noise-free "
                         "frames")
    spec = readout.readout
    if spec.nuc_temperatures_k is None:
        raise ValueError(f"camera preset {readout.name}: a retrieval on its codes needs its NUC (nuc_temperatures_k)")
    cam = run_camera(image, detector, integration_time_s, seed=seed, scenario=scenario, readout=spec,
                     output_level="dn")
    model = CameraModel.for_image(image, detector, integration_time_s, scenario, readout=spec)
    conv = converted_frame(cam, model, image.header.band_m, seed)
    d = conv.electrons[rs, cs]
    s = np.maximum(d, 0.0)
    var = op.model.noise(s)["total"] ** 2 + conv.radiometric.variance_e2(s)
    return {"camera": cam, "data": d, "var": var, "mask": conv.usable[rs, cs], "radiometric": conv.radiometric}


@dataclass
class TwoBandProblem:
    bands: list
    eps0: float
    integration_time_s: float
    seed: int
    noisy: bool
    meta: dict = field(default_factory=dict)
    law: SpotLaw = GAUSSIAN  # the parametric spot law (mitsuba_ir.analysis.inversion.spots)

    @classmethod
    def from_images(cls, mwir_image, lwir_image, integration_time_s: float = RETRIEVAL_INTEGRATION_TIME_S, seed: int = 0,
                    noisy: bool = True, scenario=None, n_sub: int = 2, margin: int = 8, defines=None,
                    frames=None, tau_scale: float = 1.0, path_scale: float = 1.0,
                    scene_xmls=None, readouts: tuple | None = None) -> TwoBandProblem:
        # size: the fields of a two-band problem, each a documented choice of the retrieval (RetrievalOptions passes
        #       them)
        """Simulate the two cameras on the renders (seeded noisy frames, as ``mitsuba-ir retrieve``; or the
        noise-free signal; or given ``frames`` (MWIR, LWIR) in electrons on the full FPA) and set up the model.
        ``tau_scale``, ``path_scale``: the estimator's atmosphere wrong by these factors (the observer-to-target
        transmission multiplies the target's terms; the path radiance over the target), for sensitivity studies.
        ``scene_xmls``: (MWIR, LWIR) scene files of the renders (default: the shipped scenes their headers name).

        Parameters
        ----------
        mwir_image, lwir_image : SpectralImage
            The renders.
        integration_time_s : float
            [s].
        seed : int
            The frames' seed.
        noisy : bool
            Noisy frames (else the noise-free signal).
        scenario : Scenario, optional
            The scenario.
        n_sub : int
            Sub-samples per pixel and axis [1].
        margin : int
            Window margin [FPA px].
        defines : dict, optional
            The scenes' ``-D`` values.
        frames : tuple of ndarray, optional
            Given frames (MWIR, LWIR) [e-].
        tau_scale : float
            Scale of the target's transmittance [1].
        path_scale : float
            Scale of the path radiance in the model [1].
        scene_xmls : tuple of path-like, optional
            The renders' scenes (default: their headers').
        readouts : tuple of CameraPreset, optional
            (MWIR, LWIR) real arrays' camera presets: the frames in codes after their NUC, converted to electrons
            (:func:`band_frames`); default the ideal arrays.

        Returns
        -------
        TwoBandProblem
        """
        sc = scenario or DEFAULT
        out = []
        for i, (img, det) in enumerate(((mwir_image, BAND_DETECTOR["mwir"]), (lwir_image, BAND_DETECTOR["lwir"]))):
            ro = readouts[i] if readouts is not None else None
            sc_i = dataclasses.replace(sc, **ro.scenario) if ro is not None else sc
            g = TargetGeometry.from_image(img, scene_xml=scene_xmls[i] if scene_xmls else None, n_sub=n_sub,
                                          defines=defines)
            op = CameraOperator(img, det, integration_time_s, sc_i, margin=margin)
            fr = band_frames(img, det, integration_time_s, seed + i, sc_i, op, ro, noisy,
                             frames[i] if frames is not None else None)
            cam, d, var, mask = fr["camera"], fr["data"], fr["var"], fr["mask"]
            rs, cs = window_slices(op)
            cov = g.coverage()
            lp_t = np.asarray(img.header.path_radiance_target, float)
            s_const = op.s_bg + op(cov[None] * (path_scale * lp_t - op.bg)[:, None, None])
            refl = reflected_on_crop(img)  # the sun reflected (where rendered) as fixed as the sky's reflection
            out.append(BandData(img.header.band or det, img, g, op, d, var, mask, s_const,
                                op(refl), cam.signal_e[rs, cs], float(tau_scale), fr["radiometric"]))
        g0 = out[0].geometry
        eps0 = float(np.median(g0.eps))
        if not 0.0 < eps0 <= 1.0:
            raise ValueError(f"the scene's emissivity {eps0} must lie in (0, 1]")
        if g0.spot_center is None:
            raise ValueError("the scene's temperature texture is not a gaussian_hotspot: no spot frame to fit in")
        return cls(out, eps0, float(integration_time_s), int(seed), bool(noisy or frames is not None),
                   {"n_sub": n_sub, "margin": margin, "scene_xmls": scene_xmls, "defines": defines,
                    "readouts": readouts, "scenario": sc})

    def with_n_sub(self, n_sub: int) -> TwoBandProblem:
        """The same problem (frames, noise, operators) with the forward model's geometry traced at ``n_sub`` x
        ``n_sub`` sub-samples per pixel inside the body.

        Parameters
        ----------
        n_sub : int
            Sub-samples per pixel and axis [1].

        Returns
        -------
        TwoBandProblem
        """
        xmls = self.meta.get("scene_xmls")
        new = copy.copy(self)
        new.bands = [copy.copy(b) for b in self.bands]
        for i, b in enumerate(new.bands):
            b.geometry = TargetGeometry.from_image(b.image, scene_xml=xmls[i] if xmls else None, n_sub=int(n_sub),
                                                   defines=self.meta.get("defines"))
        new.meta = {**self.meta, "n_sub": int(n_sub)}
        return new

    def redraw(self, seed: int, scenario=None, fpn_seed_offset: int = 0) -> TwoBandProblem:
        """The same problem with new seeded noisy frames (geometry and operators reused).

        Parameters
        ----------
        seed : int
            The seed.
        scenario : Scenario, optional
            The scenario.
        fpn_seed_offset : int
            A real array's: another array of the same make, its fixed pattern's seed offset by this [1].

        Returns
        -------
        TwoBandProblem
        """

        sc = scenario or self.meta.get("scenario") or DEFAULT
        readouts = self.meta.get("readouts")
        new = copy.copy(self)
        new.bands = []
        for i, (b, det) in enumerate(zip(self.bands, (BAND_DETECTOR["mwir"], BAND_DETECTOR["lwir"]))):
            ro = readouts[i] if readouts is not None else None
            if ro is not None and fpn_seed_offset:
                ro = dataclasses.replace(ro, readout=dataclasses.replace(
                    ro.readout, fpn_seed=ro.readout.fpn_seed + int(fpn_seed_offset)))
            sc_i = dataclasses.replace(sc, **ro.scenario) if ro is not None else sc
            fr = band_frames(b.image, det, self.integration_time_s, seed + i, sc_i, b.op, ro, True)
            nb = copy.copy(b)
            nb.data, nb.var, nb.mask, nb.radiometric = fr["data"], fr["var"], fr["mask"], fr["radiometric"]
            new.bands.append(nb)
        new.seed, new.noisy = int(seed), True
        return new

    # -- spot frame
    def spot_frame(self):
        """The spot's frame on the surface: (centre [m], normal, axial and lateral unit vectors).

        Returns
        -------
        tuple of ndarray
            (centre [m], normal [1], axial [1], lateral [1]).
        """
        g = self.bands[0].geometry
        n = g.spot_normal
        ax = g.axis - (g.axis @ n) * n
        ax /= np.linalg.norm(ax)
        lat = np.cross(n, ax)
        return g.spot_center, n, ax, lat

    def hotspot_temperature(self, g: TargetGeometry, theta) -> np.ndarray:
        """Per-hit temperature [K] of the problem's spot law (:attr:`law`) with parameters ``theta``; for the
        Gaussian the same law as the ``gaussian_hotspot`` texture (one-sided: points whose normal faces the spot
        normal).

        Parameters
        ----------
        g : TargetGeometry
            The hits.
        theta : ndarray
            The law's parameters [SI: K, m, 1 per parameter].

        Returns
        -------
        ndarray
            Per-hit temperature [K].
        """
        tp, tb, _sg, dz, dl = (float(v) for v in theta[:5])
        c, n, ax, lat = self.spot_frame()
        d = g.p - (c + dz * ax + dl * lat)
        w = self.law.weight(d @ ax, d @ lat, theta) * ((g.n @ n) > 0)
        return tb + (tp - tb) * w

    def residuals(self, theta) -> np.ndarray:
        """Noise-whitened residuals (model - data) / sigma over both bands' used pixels.

        Parameters
        ----------
        theta : ndarray
            The law's parameters [SI: K, m, 1 per parameter].

        Returns
        -------
        ndarray
            Whitened residuals [1].
        """
        r = []
        for b in self.bands:
            m = b.model(self.hotspot_temperature(b.geometry, theta), float(theta[5]), self.eps0)
            r.append(((m - b.data) / np.sqrt(b.var))[b.mask])
        return np.concatenate(r)

    def initial_guess(self) -> np.ndarray:
        """Data-driven start: eps and the body temperature from a uniform-body fit (this model) to the pixels far
        from the brightest one (where the spot does not reach), the centre at the surface point the brightest MWIR pixel
        sees, the peak from that pixel's apparent temperature, sigma = 0.3 m.  (The thesis' two-band fit there
        is biased by the reflected sky it leaves out: eps 0.28 for 0.5 on the default scene.)

        Returns
        -------
        ndarray
            The start [SI: K, m, 1 per parameter].
        """
        b1, b2 = self.bands
        models = [BandModel.from_image(b.image, b.op.det, self.integration_time_s) for b in self.bands]
        d1 = np.where(b1.mask, b1.data, -np.inf)
        q = np.unravel_index(int(np.argmax(d1)), d1.shape)
        # body: the covered FPA pixels farthest from the brightest, their signals averaged (uniform there, so
        # the blur does not matter), then the thesis' two-band fit once
        cov = _fpa_coverage(b1)
        rr, cc = np.nonzero((cov > 0.99) & b1.mask & b2.mask)
        far = np.argsort(-np.hypot(rr - q[0], cc - q[1]))[:max(20, len(rr) // 4)]

        sel = np.zeros(b1.data.shape, bool)
        sel[rr[far], cc[far]] = True

        def res(p):  # a uniform body (T, eps) with this module's full model, on those pixels only
            out = []
            for b in self.bands:
                m = b.model(np.full(len(b.geometry.pixel), p[0]), p[1], self.eps0)
                out.append(((m - b.data) / np.sqrt(b.var))[sel])
            return np.concatenate(out)

        sol = least_squares(res, [300.0, 0.5], bounds=([60.0, 0.01], [3000.0, 1.0]), x_scale=[10.0, 0.05])
        tb, eps = float(sol.x[0]), float(sol.x[1])
        # centre: mean hit position under the brightest pixel
        g = b1.geometry
        os_, sh = b1.op.os, b1.op.shift
        r0, _, c0, _ = b1.op.window
        x0, y0, w, h = g.crop
        prow, pcol = g.pixel // w + y0, g.pixel % w + x0
        sel = ((prow - sh) // os_ == q[0] + r0) & ((pcol - sh) // os_ == q[1] + c0)
        c, n, ax, lat = self.spot_frame()
        p = g.p[sel].mean(axis=0) if np.any(sel) else c
        dz, dl = float((p - c) @ ax), float((p - c) @ lat)
        s = b1.data[q] - b1.s_const[q]
        tp = _solve_temperature(lambda t: eps * float(models[0].emission(t, 3)) / 1.0, s)
        tp = max(tp if np.isfinite(tp) else 2 * tb, tb + 50.0)
        return self.law.start(np.array([tp, tb, 0.3, dz, dl, eps]))


def _solve_temperature(f, target):
    lo, hi = 50.0, 5000.0
    if not (f(lo) < target < f(hi)):
        return float("nan")
    return float(brentq(lambda t: f(t) - target, lo, hi))


def _fpa_coverage(b: BandData) -> np.ndarray:
    """Coverage of each window FPA pixel by the target (from the traced hits), window-shaped."""
    g, op = b.geometry, b.op
    x0, y0, w, h = g.crop
    H, W = b.image.radiance.shape[1:]
    full = np.zeros((H, W))
    full[y0:y0 + h, x0:x0 + w] = g.coverage()
    r0, r1, c0, c1 = op.window
    return fpa_sum(full, op.os, "det_center" if op.shift else "edge_center")[r0:r1, c0:c1] / op.os**2
