"""At-aperture spectral EXR -> what the IR camera records (thesis sections 3.3-3.4; render -> camera stage).

Per wavelength bin k (centre lambda_k, width Delta lambda_k):

1. image-plane irradiance E_k = tau_opt tau_filter (A_eff / s_img^2) L_k  [W/(m^2 nm)]
   (eqs. 3.14-3.22; s_img from the lens equation 3.1);
2. blur by MTF_sys,k = MTF_opt MTF_atm [MTF_jitter] on the render grid (eq. 3.30) with a
   differentiable FFT op;
3. flux per render pixel phi = E dx^2 [W/nm] (3.31), photons phi_q = lambda/(h c) phi (3.32);
4. sum over each FPA pixel (25 um, alignment ``edge_center`` or ``det_center``);
5. electrons S = tau sum_k eta(lambda_k) phi_q,k Delta lambda_k  (eqs. 2.33, 3.33, 3.34).

The pixel footprint is applied by the integration of step 4.  The thesis also
multiplies eq. 3.30 by MTF_det and MTF_samp *and* integrates over pixels, which
applies the footprint two more times; that is available as
``thesis_pixel_mtf=True`` and off by default.

Three paths compute S, the same numbers to float rounding: the default :func:`fpa_signal_crop` (NumPy/SciPy FFTs
of the source's bounding box and the optics' pass band only), :func:`fpa_signal_fast` (every bin's whole padded
frame) and :func:`fpa_signal` (Dr.Jit, differentiable through the FFT ``CustomOp``: ``run_camera(fast=False)``).
The radiance -> electrons weights of all three are :mod:`mitsuba_ir.camera.signal`'s; noise terms follow
:mod:`mitsuba_ir.camera.noise`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft

from mitsuba_ir.camera import mtf as M
from mitsuba_ir.camera import temporal
from mitsuba_ir.camera.detectors import Detector
from mitsuba_ir.camera.display import agc
from mitsuba_ir.camera.fftconv import apply_mtf, padded_size, rfft_frequencies
from mitsuba_ir.camera.model import CameraModel, camera_detector
from mitsuba_ir.camera.mtf import system_mtf
from mitsuba_ir.camera.noise import NOISE_NAMES
from mitsuba_ir.camera.nuc import NucTable, calibrated
from mitsuba_ir.camera.readout import FixedPattern
from mitsuba_ir.camera.signal import image_gain, signal_weight
from mitsuba_ir.config.motion import Motion
from mitsuba_ir.config.optics import Optics
from mitsuba_ir.config.readout import OUTPUT_LEVELS, ReadoutSpec
from mitsuba_ir.config.scenario import BAND_DETECTOR, CAMERA_INTEGRATION_TIME_S, DEFAULT
from mitsuba_ir.io.header import CameraHeader, RenderHeader
from mitsuba_ir.io.optional import require
from mitsuba_ir.io.provenance import cf_attributes
from mitsuba_ir.kernel.runtime import dr as _drjit
from mitsuba_ir.kernel.runtime import jit_backend

ALIGNMENTS = ("edge_center", "det_center")


def _dr():
    return jit_backend()


#: the ``frame`` variable's attributes at each output level
_LEVEL_ATTRS = {"electrons": {"units": "count", "long_name": "noisy frame, clipped at the full well (electrons)"},
                "dn": {"units": "1", "long_name": "digital numbers (after the NUC where there is one)"},
                "display": {"units": "1", "long_name": "8-bit AGC display"},
                "radiance": {"units": "W m-2 sr-1", "long_name": "apparent band radiance (blurred, noise-free)"}}


@dataclass
class CameraResult:
    """Outputs of Table 4.2 on the FPA grid (numpy float64 unless noted).

    irradiance_w_m2: band-integrated image-plane irradiance on the render grid [W/m^2] (blurred);
    photon_flux: photons/s per FPA pixel (band); signal_e: photo-electrons per pixel;
    noise: {name: e- rms} (seven terms + total); snr; frame: noisy frame [e-], clipped at the full well (a real
    array's: the sense-node signal with its fixed pattern); signal_dr: the Dr.Jit tensor of signal_e (for
    gradients); saturated: bool mask of the pixels whose mean charge (signal + dark) reaches the full well (or the
    ADC's top code) (their SNR is that of an unsaturated detector). A real array (``CameraOptions.readout`` with an
    ADC) adds ``dn_raw`` (the raw codes [DN]), ``dn`` (after the NUC and bad-pixel replacement, rounded and clipped
    to the ADC's codes [DN]), ``display`` (8-bit AGC of ``dn``), its ``fixed_pattern`` and ``nuc``;
    ``apparent_radiance``: the blurred band radiance per FPA pixel [W m-2 sr-1]; ``output_level``: which of these
    the camera EXR's ``frame`` channel holds (:attr:`level_frame`)."""

    irradiance_w_m2: np.ndarray
    photon_flux: np.ndarray
    signal_e: np.ndarray
    noise: dict
    snr: np.ndarray
    frame: np.ndarray
    header: CameraHeader | None = None
    signal_dr: object = None
    saturated: np.ndarray | None = None
    output_level: str = "electrons"
    dn_raw: np.ndarray | None = None
    dn: np.ndarray | None = None
    display: np.ndarray | None = None
    apparent_radiance: np.ndarray | None = None
    fixed_pattern: FixedPattern | None = None
    nuc: NucTable | None = None

    @property
    def level_frame(self) -> np.ndarray:
        """The frame at the output level (the camera EXR's ``frame`` channel): ``electrons`` [e-], ``dn`` (integer
        codes after the NUC where there is one) [DN], ``display`` (8-bit AGC) [display counts], ``radiance`` (the
        apparent band radiance, noise-free) [W m-2 sr-1]."""
        return {"electrons": self.frame, "dn": self.dn, "display": self.display,
                "radiance": self.apparent_radiance}[self.output_level]

    def to_xarray(self):
        """This result as a CF-1.10 xarray Dataset on the FPA grid (y, x; 0-based row and column coordinates): signal
        and noise terms in electrons (UDUNITS ``count``), photon flux [``count s-1``], SNR, the noisy frame, the
        saturation flag; the camera header's fields as attributes.

        Returns
        -------
        xarray.Dataset
            The result on the FPA grid (units in each variable's attributes).
        """
        xr = require("xarray", "a camera result as an xarray Dataset")

        data = {"signal_e": (("y", "x"), self.signal_e, {"units": "count", "long_name": "signal (photo-electrons)"}),
                "photon_flux": (("y", "x"), self.photon_flux, {"units": "count s-1", "long_name": "in-band photon flux (photons per second)"}),
                "snr": (("y", "x"), self.snr, {"units": "1", "long_name": "signal-to-noise ratio (eq. 3.38)"}),
                "frame": (("y", "x"), self.level_frame, _LEVEL_ATTRS[self.output_level])}
        if self.output_level != "electrons":
            data["frame_e"] = (("y", "x"), self.frame, _LEVEL_ATTRS["electrons"])
        for k, v in self.noise.items():
            data[f"noise_{k}"] = (("y", "x"), np.asarray(v, float), {"units": "count", "long_name": f"{k} noise (rms electrons)"})
        if self.saturated is not None:
            data["saturated"] = (("y", "x"), self.saturated.astype(np.int8), {"units": "1", "long_name": "full well reached"})
        if self.dn is not None:  # a real array: its codes before and after the NUC, its display
            data["dn_raw"] = (("y", "x"), self.dn_raw.astype(np.uint32), {"units": "1", "long_name": "raw digital number"})
            data["dn"] = (("y", "x"), self.dn.astype(np.uint32), {"units": "1", "long_name": "digital number after the NUC and bad-pixel replacement" if self.nuc is not None else "digital number"})
            data["display"] = (("y", "x"), self.display, {"units": "1", "long_name": "8-bit AGC display"})
        if self.apparent_radiance is not None:
            data["apparent_radiance"] = (("y", "x"), self.apparent_radiance, {"units": "W m-2 sr-1", "long_name": "apparent band radiance (blurred, noise-free)"})

        attrs = cf_attributes("mitsuba-ir camera: FPA signal, noise and SNR")
        attrs.update({k: (int(v) if isinstance(v, bool) else v) for k, v in self.header.as_dict().items()})
        ny, nx = self.snr.shape
        coords = {"y": ("y", np.arange(ny), {"units": "1", "long_name": "FPA row (0-based)", "axis": "Y"}),
                  "x": ("x", np.arange(nx), {"units": "1", "long_name": "FPA column (0-based)", "axis": "X"})}
        return xr.Dataset(data, coords=coords, attrs=attrs)


def fpa_layout(shape, oversampling: float, alignment: str = "edge_center") -> tuple:
    """(os, shift, nh, nw): integer oversampling, render-pixel shift of the FPA grid (os/2 for
    ``det_center``), and the FPA size for a render grid of ``shape`` (H, W).

    Parameters
    ----------
    shape : tuple of int
        The render's (H, W) [px].
    oversampling : float
        Render pixels per FPA pixel [1].
    alignment : {"edge_center", "det_center"}
        The FPA grid's alignment.

    Returns
    -------
    tuple
        (os [1], shift [render px], nh, nw [FPA px]).
    """
    if alignment not in ALIGNMENTS:
        raise ValueError(f"alignment must be one of {ALIGNMENTS}, got {alignment!r}")
    os_ = int(round(oversampling))
    if os_ < 1 or abs(os_ - oversampling) > 1e-9:
        raise ValueError(f"camera needs an integer oversampling >= 1 (film_size a multiple of the FPA), got {oversampling}")
    if alignment == "det_center" and os_ % 2:
        raise ValueError("alignment det_center needs an even oversampling (half-pixel shift on the render grid)")
    shift = os_ // 2 if alignment == "det_center" else 0
    H, W = shape[-2:]
    return os_, shift, (H - shift) // os_, (W - shift) // os_


def fpa_sum(img, oversampling: float, alignment: str = "edge_center"):
    """Sum (..., H, W) render pixels into FPA pixels (..., nh, nw) (eq. 3.33): the one FPA
    integration of the camera, for NumPy arrays and (differentiably) for 2-D Dr.Jit tensors.

    Parameters
    ----------
    img : ndarray or Dr.Jit tensor, shape (..., H, W)
        Per render pixel [any extensive unit].
    oversampling : float
        [1].
    alignment : str
        As in :func:`fpa_layout`.

    Returns
    -------
    ndarray or Dr.Jit tensor, shape (..., nh, nw)
        Per FPA pixel [unit of img].
    """
    shape = tuple(img.shape)
    os_, shift, nh, nw = fpa_layout(shape, oversampling, alignment)
    if isinstance(img, np.ndarray):
        x = img[..., shift:shift + nh * os_, shift:shift + nw * os_]
        return x.reshape(*x.shape[:-2], nh, os_, nw, os_).sum(axis=(-3, -1))

    dr = _drjit()
    if len(shape) != 2:
        raise ValueError(f"fpa_sum: Dr.Jit input must be 2-D (H, W), got shape {shape}")
    x = img if (shift == 0 and shape == (nh * os_, nw * os_)) else \
        img[shift:shift + nh * os_, shift:shift + nw * os_]
    y = dr.reshape(type(x), x, (nh, os_, nw, os_))
    return dr.sum(dr.sum(y, axis=3), axis=1)


def background_radiance(image) -> np.ndarray:
    """Per-bin uniform background [W/(m^2 sr nm)] of a rendered image: the observer-to-space path
    radiance from its header, else (foreign files) its corner pixel.

    Parameters
    ----------
    image : SpectralImage
        The render.

    Returns
    -------
    ndarray, shape (K,)
        [W m-2 sr-1 nm-1].
    """
    key = RenderHeader.attribute("path_radiance_space")
    if key in image.attrs:
        return np.asarray(image.header.path_radiance_space, np.float64)
    return np.asarray(image.radiance[:, 0, 0], np.float64)


def fpa_signal(radiance, lam_m, dlam_nm, dx_img_m: float, oversampling: int, det: Detector,
               integration_time_s: float, optics: Optics = Optics(), s_img_m: float | None = None,
               alignment: str = "edge_center", thesis_pixel_mtf: bool = False, pixel_m: float = 25e-6,
               background=None):
    # size: the differentiable path takes each physical input explicitly, so that any of them may carry gradients
    """Differentiable core: at-aperture radiance (K, H, W) [W/(m^2 sr nm)] (Dr.Jit tensor or numpy)
    -> (signal electrons per FPA pixel (Dr.Jit TensorXf, (H/os', W/os')), blurred irradiance (K,H,W)).

    ``background``: (K,) uniform radiance [W/(m^2 sr nm)] removed before the zero-padded
    convolution and restored after (a blurred uniform field is uniform); default: the corner pixel.
    ``radiance`` may carry gradients (e.g. w.r.t. temperatures).

    Parameters
    ----------
    radiance : ndarray or Dr.Jit tensor, shape (K, H, W)
        At-aperture radiance [W m-2 sr-1 nm-1].
    lam_m : ndarray, shape (K,)
        Bin centres [m].
    dlam_nm : float or ndarray
        Bin widths [nm].
    dx_img_m : float
        Render pixel in the image plane [m].
    oversampling : int
        [1].
    det : Detector
        The detector.
    integration_time_s : float
        Integration time [s].
    optics : Optics
        The optics.
    s_img_m : float, optional
        Image distance [m].
    alignment : str
        As in :func:`fpa_layout`.
    thesis_pixel_mtf : bool
        With the pixel MTFs.
    pixel_m : float
        Pixel pitch [m].
    background : ndarray, optional
        (K,) uniform radiance [W m-2 sr-1 nm-1].

    Returns
    -------
    signal : Dr.Jit TensorXf
        Electrons per FPA pixel [e-].
    irradiance : ndarray or tensor, shape (K, H, W)
        Blurred image-plane irradiance [W m-2 nm-1].
    """
    dr, m = _dr()
    os_ = fpa_layout(tuple(radiance.shape), oversampling, alignment)[0]  # also validates the alignment
    L = radiance if not isinstance(radiance, np.ndarray) else m.TensorXf(radiance.astype(np.float32))
    K, H, W = L.shape
    lam = np.asarray(lam_m, float)
    s_img = s_img_m if s_img_m is not None else optics.focal_length_m
    geo = image_gain(optics, lam, s_img)  # (K,)
    E = L * m.TensorXf(np.repeat(geo, H * W).astype(np.float32), (K, H, W))
    if background is None:
        E_np_bg = np.asarray(E.array, np.float64).reshape(K, H, W)[:, 0, 0]  # a corner pixel: background
    else:
        E_np_bg = geo * np.asarray(background, np.float64)
    bgT = m.TensorXf(np.repeat(E_np_bg, H * W).astype(np.float32), (K, H, W))
    Eb = apply_mtf(E - bgT, lambda k, fx, fy: system_mtf(lam[k], fx, fy, optics, pixel_m, thesis_pixel_mtf),
                   dx_img_m) + bgT
    # photons per render pixel per nm, weighted by eta and d lambda -> electrons per second
    eta = det.quantum_efficiency(lam)
    w = signal_weight(lam, dlam_nm, dx_img_m, eta)  # (K,) [e-/s per (W/(m^2 nm))]
    rate = dr.sum(Eb * m.TensorXf(np.repeat(w, H * W).astype(np.float32), (K, H, W)), axis=0)  # (H, W) e-/s
    # FPA integration: shift for det_center, then block sums of os x os render pixels
    sig = fpa_sum(rate, os_, alignment) * integration_time_s
    return sig, Eb


def fpa_signal_fast(image, camera: CameraModel, alignment: str = "edge_center", thesis_pixel_mtf: bool = False,
                    pixel_m: float = 25e-6):
    """NumPy fast path of :func:`fpa_signal` for a rendered image (no gradients): the same model with
    the camera's MTF (:meth:`CameraModel.mtf`: the radial table :func:`~mitsuba_ir.camera.mtf.radial_mtf_stack` and
    the line of sight's motion; the thesis' separable pixel MTF multiplied on the 2-D grid), float32 FFTs one bin at a time, the background exactly uniform; ``camera`` the
    :class:`~mitsuba_ir.camera.model.CameraModel` (optics, detector, image distance, integration time).  Returns
    (signal electrons per FPA pixel, float64; blurred image-plane irradiance per bin (K, H, W), float32).

    Parameters
    ----------
    image : SpectralImage
        The render.
    camera : CameraModel
        The camera.
    alignment : str
        As in :func:`fpa_layout`.
    thesis_pixel_mtf : bool
        With the pixel MTFs.
    pixel_m : float
        Pixel pitch [m].

    Returns
    -------
    signal : ndarray
        Electrons per FPA pixel [e-].
    irradiance : ndarray, shape (K, H, W)
        [W m-2 nm-1].
    """

    lam = np.asarray(image.wavelength_m, float)
    hdr = image.header
    dlam = hdr.bin_widths_nm
    dx = hdr.image_plane_pixel_m
    os_ = fpa_layout(image.radiance.shape, hdr.oversampling, alignment)[0]
    K, H, W = image.radiance.shape
    integration_time_s = camera.integration_time_s
    geo = camera.image_gain(lam)  # (K,)
    bg = geo * background_radiance(image)  # uniform image-plane irradiance per nm, (K,)
    # 2 x the frame, as fpa_signal: the study's tighter support padding (frame + crop + 256 px) is 1.6x cheaper
    # but lets wrapped PSF tails reach the frame edge at 3e-4 of the signal; this keeps every pixel within 1e-5
    pad = (padded_size(H), padded_size(W))
    fx, fy = rfft_frequencies(pad, dx)
    mtf = camera.mtf(lam, fx, fy)
    if thesis_pixel_mtf:
        mtf = mtf * (M.detector_mtf(fx, fy, pixel_m) * M.sampling_mtf(fx, fy, pixel_m))[None]
    w = camera.electron_rate(lam, dlam, dx)  # (K,) e-/s per (W/(m^2 nm))
    Eb = np.empty((K, H, W), np.float32)
    rate = np.zeros((H, W), np.float64)
    for k in range(K):  # one bin at a time: memory stays ~ 2 padded planes
        e = image.radiance[k].astype(np.float32) * np.float32(geo[k]) - np.float32(bg[k])
        spec = sfft.rfft2(e, s=pad, workers=-1)
        spec *= mtf[k].astype(np.float32)
        Eb[k] = sfft.irfft2(spec, s=pad, workers=-1)[:H, :W] + np.float32(bg[k])
        rate += Eb[k] * w[k]
    return fpa_sum(rate, os_, alignment) * integration_time_s, Eb


def source_window(e: np.ndarray) -> tuple:
    """(y0, y1, x0, x1): the bounding box of the nonzero (True) pixels of a (K, H, W) stack (the whole frame when
    every pixel differs from the background; an empty box (0, 0, 0, 0) when none does).

    Parameters
    ----------
    e : ndarray of bool, shape (K, H, W)
        Where the image differs from its background.

    Returns
    -------
    tuple of int
        (y0, y1, x0, x1) [px].
    """
    nz = np.any(e != 0, axis=0)
    rows, cols = np.flatnonzero(nz.any(axis=1)), np.flatnonzero(nz.any(axis=0))
    if rows.size == 0:
        return 0, 0, 0, 0
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def pruned_spectrum(x: np.ndarray, y0: int, x0: int, pad: tuple, my: int, mx: int) -> np.ndarray:
    """Unnormalised DFT, on the (Py, Px) zero-padded frame, of a (h, w) block placed at (y0, x0), at the rfft
    frequencies |m_y| <= my (FFT order: rows 0..my, then Py-my..Py-1) and 0 <= m_x <= mx: the full-frame rfft2
    restricted to the band the MTF passes, from FFTs of the block's own rows and of only the kept columns.

    Parameters
    ----------
    x : ndarray, shape (h, w)
        The block [any unit].
    y0, x0 : int
        Its place in the frame [px].
    pad : tuple of int
        The padded grid (Py, Px) [px].
    my, mx : int
        The kept band's half-height and width (:func:`kept_band`) [1].

    Returns
    -------
    ndarray, shape (rows of the band, mx + 1)
        The spectrum [unit x px^2].
    """
    h, w = x.shape
    row = sfft.rfft(x, n=pad[1], axis=1, workers=-1)[:, :mx + 1]
    row *= np.exp(-2j * np.pi * np.arange(mx + 1) * x0 / pad[1]).astype(row.dtype)[None]
    col = sfft.fft(row, n=pad[0], axis=0, workers=-1)
    keep = np.r_[0:my + 1, pad[0] - my:pad[0]] if 2 * my + 1 < pad[0] else np.arange(pad[0])
    col = col[keep]
    col *= np.exp(-2j * np.pi * keep * y0 / pad[0]).astype(col.dtype)[:, None]
    return col


def fpa_signal_crop(image, camera: CameraModel, alignment: str = "edge_center", thesis_pixel_mtf: bool = False,
                    pixel_m: float = 25e-6, irradiance: bool = True):
    """The camera's NumPy path restricted to where the image differs from its uniform background: the model of
    :func:`fpa_signal_fast` (the same zero-padded periodic convolution: the same numbers to float32 rounding) in
    frequency space, where the work is. The optics pass nothing above nu_c = 1/(lambda_min F#) [cycles/m], so the
    padded spectrum is needed only for |nu| <= nu_c (:func:`kept_band`), and the source (image minus the per-bin
    background, which a blur leaves uniform) only on its bounding box. Per bin: FFTs of the box's rows, then of
    the kept columns (:func:`pruned_spectrum`); the bins weighted (QE, lambda/(h c), bin widths) and summed in
    frequency space; the FPA integration a product and a fold of the os^2 aliases (:func:`_fpa_fold`).

    Returns (signal electrons per FPA pixel, photon flux per FPA pixel [photons/s] (band), band-integrated
    blurred image-plane irradiance on the render grid [W/m^2] (None when ``irradiance`` is False)).

    Parameters
    ----------
    image : SpectralImage
        The render.
    camera : CameraModel
        The camera.
    alignment : str
        As in :func:`fpa_layout`.
    thesis_pixel_mtf : bool
        With the pixel MTFs.
    pixel_m : float
        Pixel pitch [m].
    irradiance : bool
        Also return the blurred irradiance.

    Returns
    -------
    signal : ndarray
        [e-] per FPA pixel.
    photon_flux : ndarray
        [photons s-1] per FPA pixel.
    irradiance : ndarray or None
        [W m-2 nm-1], shape (K, H, W).
    """
    lam = np.asarray(image.wavelength_m, float)
    hdr = image.header
    dlam = hdr.bin_widths_nm
    dx = hdr.image_plane_pixel_m
    os_, shift, nh, nw = fpa_layout(image.radiance.shape, hdr.oversampling, alignment)
    K, H, W = image.radiance.shape
    optics, integration_time_s = camera.optics, camera.integration_time_s
    geo = camera.image_gain(lam)  # (K,)
    bg_rad = background_radiance(image)
    bg = geo * bg_rad  # uniform image-plane irradiance per nm, (K,)
    pad = _fpa_padding(H, W, os_)
    w_sig = camera.electron_rate(lam, dlam, dx)  # (K,) e-/s per (W/(m^2 nm))
    w_ph = camera.photon_rate(lam, dlam, dx)  # photons/s per (W/(m^2 nm))
    # the uniform part, exactly: os^2 render pixels per FPA pixel
    S_bg, P_bg, I_bg = (float(np.dot(w_sig, bg)) * os_ * os_, float(np.dot(w_ph, bg)) * os_ * os_,
                        float(np.dot(dlam, bg)))
    (y0, y1, x0, x1), e_all = _source_box(image.radiance, bg_rad)
    if y1 == y0:
        return (np.full((nh, nw), S_bg * integration_time_s), np.full((nh, nw), P_bg),
                np.full((H, W), I_bg) if irradiance else None)
    # the band the optics pass (all of it if the cutoff lies beyond the render grid's Nyquist frequency)
    ky, my, mx, fx, fy = kept_band(pad, dx, 1.0 / (float(lam.min()) * optics.f_number))
    mtf = _band_mtf(lam, fx, fy, camera, pixel_m if thesis_pixel_mtf else None)
    acc_s = np.zeros(fx.shape, np.complex128)
    acc_p = np.zeros(fx.shape, np.complex128)
    acc_i = np.zeros(fx.shape, np.complex128) if irradiance else None
    for k in range(K):  # one bin at a time: memory ~ the kept band of one bin
        spec = pruned_spectrum(e_all[k] * np.float32(geo[k]), y0, x0, pad, my, mx) * mtf[k]
        acc_s += w_sig[k] * spec
        acc_p += w_ph[k] * spec
        if irradiance:
            acc_i += dlam[k] * spec

    if camera.rolling:  # each FPA row its own time: the rows' shifted evaluation, then the pixels' sums
        S, ph, irr = _rolling_outputs(camera, (acc_s, acc_p, acc_i), ky, mx, pad, dx, (H, W), os_, alignment, nh)
        return ((S + S_bg) * integration_time_s, ph + P_bg, irr + I_bg if irradiance else None)

    def fpa(acc):
        return _fpa_fold(acc, ky, mx, pad, os_, shift, (nh, nw))

    S = (fpa(acc_s) + S_bg) * integration_time_s
    ph = fpa(acc_p) + P_bg
    irr = None
    if irradiance:
        out = np.zeros((pad[0], pad[1] // 2 + 1), np.complex64)
        out[ky, :mx + 1] = acc_i
        irr = sfft.irfft2(out, s=pad, workers=-1)[:H, :W].astype(np.float64) + I_bg
    return S, ph, irr


def _rolling_outputs(camera: CameraModel, accs: tuple, ky, mx: int, pad: tuple, dx: float, shape: tuple, os_: int,
                     alignment: str, nh: int) -> tuple:
    # size: the crop path's band layout (rows, columns, padding, grid) travels as it is
    """A rolling shutter's signal, photon flux and irradiance (without their uniform parts): each band spectrum of
    ``accs`` evaluated on the render grid with every render row shifted as its FPA row
    (:func:`~mitsuba_ir.camera.temporal.rolling_shifts_m`; the FPA row of render row u is (u + shift) // os), then
    summed over the FPA pixels."""
    H, W = shape
    shift = fpa_layout(shape, os_, alignment)[1]
    sx, sy = temporal.rolling_shifts_m(camera.motion, camera.optics.focal_length_m, nh)
    row = np.clip((np.arange(H) - shift) // os_, 0, nh - 1)
    keep = ky if np.ndim(ky) == 1 else np.asarray(ky).ravel()
    todo = [a for a in accs if a is not None]
    imgs = temporal.shifted_rows(np.stack(todo), keep, mx, pad, dx, shape, sx[row], sy[row])
    S, ph = fpa_sum(imgs[0], os_, alignment), fpa_sum(imgs[1], os_, alignment)
    return S, ph, (imgs[2] if len(todo) > 2 else None)


def _source_box(rad, bg_rad):
    """((y0, y1, x0, x1), the source): the bounding box of the render pixels that differ from the per-bin uniform
    background ``bg_rad``, and the image minus the background on it (zero outside the box)."""
    bg32 = bg_rad.astype(np.float32)
    y0, y1, x0, x1 = source_window(rad != bg32[:, None, None])
    return (y0, y1, x0, x1), rad[:, y0:y1, x0:x1] - bg32[:, None, None]


def _fpa_padding(H: int, W: int, os_: int) -> tuple:
    """The padded grid of :func:`fpa_signal_crop`: 2 x the frame (as :func:`fpa_signal_fast`), rounded so the FPA grid
    divides it."""
    from mitsuba_ir.camera.fftconv import padded_size  # lazy: loads NumPy only where it is used

    return tuple(n if n % os_ == 0 else os_ * sfft.next_fast_len(-(-n // os_), real=True)
                 for n in (padded_size(H), padded_size(W)))


def _band_mtf(lam, fx, fy, camera: CameraModel, thesis_pixel_m: float | None):
    """The camera's MTF per bin on the kept band (:meth:`CameraModel.mtf`), times the thesis' detector and sampling
    MTFs of pixel ``thesis_pixel_m`` [m] where given."""
    mtf = camera.mtf(lam, fx, fy)
    if thesis_pixel_m is not None:
        mtf = mtf * (M.detector_mtf(fx, fy, thesis_pixel_m) * M.sampling_mtf(fx, fy, thesis_pixel_m))[None]
    return mtf


def kept_band(pad: tuple, dx: float, nu_c: float):
    """The frequencies the optics pass on the padded grid ``pad`` of pixel ``dx`` [m] with cutoff ``nu_c``
    [cycles/m]: all of it where the cutoff lies beyond the grid's Nyquist frequency.

    Parameters
    ----------
    pad : tuple of int
        (Py, Px) [px].
    dx : float
        The grid's pixel [m].
    nu_c : float
        The optics' cutoff [cycles/m].

    Returns
    -------
    ky : ndarray of int
        The kept rows' indices in FFT order.
    my, mx : int
        The band's half-height and its columns 0..mx of the real FFT [1].
    fx, fy : ndarray, shape (len(ky), mx + 1)
        Their frequencies [cycles/m].
    """
    my = min(pad[0] // 2, int(np.ceil(nu_c * pad[0] * dx)) + 1)
    mx = min(pad[1] // 2, int(np.ceil(nu_c * pad[1] * dx)) + 1)
    ky = np.r_[0:my + 1, pad[0] - my:pad[0]] if 2 * my + 1 < pad[0] else np.arange(pad[0])
    fy = np.fft.fftfreq(pad[0], dx)[ky][:, None] * np.ones((1, mx + 1))
    fx = np.fft.rfftfreq(pad[1], dx)[:mx + 1][None, :] * np.ones((len(ky), 1))
    return ky, my, mx, fx, fy


def _fpa_fold(acc, ky, mx: int, pad: tuple, os_: int, shift: int, shape: tuple) -> np.ndarray:
    """The FPA integration of a kept band ``acc`` of a padded spectrum: a box of os x os render pixels from
    (shift, shift), then every os-th pixel, i.e. a product with the box's transform and a fold of the os aliases per
    axis onto the FPA's own grid; one small inverse FFT gives the FPA image ``shape``."""
    my_s = np.where(ky <= pad[0] // 2, ky, ky - pad[0])  # signed frequency indices of the kept rows
    mx_s = np.r_[-np.arange(mx, 0, -1), np.arange(mx + 1)]  # the x half completed to both signs

    def box(m, n):
        return np.exp(2j * np.pi * m * shift / n) * sum(np.exp(2j * np.pi * m * j / n) for j in range(os_))

    by, bx = box(my_s, pad[0]), box(mx_s, pad[1])
    nc = (pad[0] // os_, pad[1] // os_)
    row_of = np.full(pad[0], -1)
    row_of[ky] = np.arange(len(ky))
    neg_rows = row_of[(-ky) % pad[0]]  # the row of -m_y for every kept m_y (the kept set is symmetric)
    both = np.concatenate([np.conj(acc[neg_rows][:, :0:-1]), acc], axis=1)  # F(m_y, -m_x) = F*(-m_y, m_x)
    both *= by[:, None] * bx[None, :]
    g = np.zeros(nc, np.complex128)
    np.add.at(g, ((my_s % nc[0])[:, None], (mx_s % nc[1])[None, :]), both)
    return np.fft.ifft2(g).real[:shape[0], :shape[1]] / (os_ * os_)


@dataclass(frozen=True)
class CameraOptions:
    """How :func:`run_camera` models the camera (besides the detector and the integration time).

    ``optics``: default the scenario's (:meth:`mitsuba_ir.config.scenario.Scenario.optics`); ``alignment``:
    ``edge_center`` or ``det_center``; ``thesis_pixel_mtf``: also MTF_det x MTF_samp (the thesis' eq. 3.30);
    ``seed``: of the noisy frame; ``scenario``: default :data:`~mitsuba_ir.config.scenario.DEFAULT`;
    ``table_cutoffs``: dark current from Table 4.1's cutoff wavelengths (thesis switch); ``fast``: the NumPy path
    (default): :func:`fpa_signal_crop` (the source's bounding box and the optics' pass band only), or with
    ``full_frame`` :func:`fpa_signal_fast` (every bin's whole padded frame; the same numbers, 5-8x the time);
    ``fast=False``: the differentiable Dr.Jit path :func:`fpa_signal` (``signal_dr`` then carries the Dr.Jit
    tensor); ``allow_band_mismatch``: accept a detector whose response ends before the render's band begins;
    ``readout``: the array's ADC, fixed pattern and NUC (:class:`~mitsuba_ir.config.readout.ReadoutSpec`; None: the
    thesis' ideal array); ``output_level``: what the ``frame`` channel holds (``radiance``, ``electrons``, ``dn``,
    ``display``; ``dn`` and ``display`` need an ADC); ``agc``: the display's AGC mode (``plateau``, ``linear``);
    ``motion``: the line of sight's motion during the frame (:class:`~mitsuba_ir.config.motion.Motion`: smear, jitter
    from a PSD, a rolling shutter; None: still), on the NumPy paths (a rolling shutter on the default one)."""

    optics: Optics | None = None
    alignment: str = "edge_center"
    thesis_pixel_mtf: bool = False
    seed: int = 0
    scenario: object = None
    table_cutoffs: bool = False
    fast: bool = True
    full_frame: bool = False
    allow_band_mismatch: bool = False
    readout: ReadoutSpec | None = None
    output_level: str = "electrons"
    agc: str = "plateau"
    motion: Motion | None = None

    def __post_init__(self):
        if self.output_level not in OUTPUT_LEVELS:
            raise ValueError(f"output level must be one of {', '.join(OUTPUT_LEVELS)}, got {self.output_level!r}")
        if self.output_level in ("dn", "display") and (self.readout is None or self.readout.adc_bits is None):
            raise ValueError(f"output level {self.output_level} needs an ADC: give --adc-bits or a camera --preset")
        if self.motion is not None and self.motion.moves and not self.fast:
            raise ValueError("line-of-sight motion is modelled on the NumPy camera paths (fast=True), not on the "
                             "differentiable one")
        if self.motion is not None and self.motion.rolling and self.full_frame:
            raise ValueError("a rolling shutter is modelled on the default camera path, not with full_frame")


def _checked_input(image, det, integration_time_s: float, allow_band_mismatch: bool) -> RenderHeader:
    """The image's render header, validated, and the input checked: a finite integration time > 0, finite
    non-negative radiance, a detector that responds to the band (ValueError naming what is wrong)."""
    if not integration_time_s > 0:
        raise ValueError(f"integration time must be > 0 s, got {integration_time_s}")
    hdr = image.header  # validated once: HeaderError (a ValueError) naming the attribute
    edges = np.asarray(hdr.bin_edges_nm, float)
    cut_m = det.cutoff_m()
    if cut_m <= edges[0] * 1e-9 and not allow_band_mismatch:
        band = hdr.band or ""
        raise ValueError(f"detector {det.name} (cutoff {cut_m * 1e6:.2f} um) does not respond to the render's "
                         f"{band + ' ' if band else ''}band {edges[0] / 1e3:.2f}-{edges[-1] / 1e3:.2f} um; choose a "
                         "detector that covers it (insb: MWIR, hgcdte: LWIR) or allow the mismatch deliberately")
    bad = int(np.count_nonzero(~np.isfinite(image.radiance)))
    if bad:
        raise ValueError(f"spectral EXR radiance holds {bad} non-finite value(s) (NaN or inf); refusing to blur them "
                         "into every pixel")
    if np.any(image.radiance < 0):
        raise ValueError(f"spectral EXR radiance holds {int(np.count_nonzero(image.radiance < 0))} negative value(s)")
    if not np.isfinite(integration_time_s):
        raise ValueError(f"integration time must be finite, got {integration_time_s}")
    return hdr


def default_detector(image) -> str:
    """The detector of the render's band (:data:`mitsuba_ir.config.scenario.BAND_DETECTOR`); ValueError for a band
    without one.

    Parameters
    ----------
    image : SpectralImage
        The render.

    Returns
    -------
    str
    """
    band = image.header.band or ""
    if band not in BAND_DETECTOR:
        raise ValueError(f"header band {band!r} has no default detector; name one")
    return BAND_DETECTOR[band]


def run_camera(image, detector="insb", integration_time_s: float = CAMERA_INTEGRATION_TIME_S,
               options: CameraOptions | None = None, **option_values) -> CameraResult:
    """Full camera model for a :class:`mitsuba_ir.io.spectral_exr.SpectralImage` from the renderer: ``detector``
    (a name or a :class:`~mitsuba_ir.camera.detectors.Detector`), ``integration_time_s`` [s], ``options`` a
    :class:`CameraOptions` or its fields as keywords (``seed=3, alignment="det_center"``).  A detector whose
    response ends (cutoff wavelength hc/Eg) before the render's band begins sees nothing of it: ValueError naming
    both, unless ``allow_band_mismatch`` (a deliberate choice).

    Parameters
    ----------
    image : SpectralImage
        The render.
    detector : str or Detector
        The detector.
    integration_time_s : float
        [s].
    options : CameraOptions, optional
        The camera's options.
    **option_values
        :class:`CameraOptions` fields as keywords.

    Returns
    -------
    CameraResult
    """
    if options is not None and option_values:
        raise TypeError("run_camera: give options= or option keywords, not both")
    o = options if options is not None else CameraOptions(**option_values)
    sc = o.scenario or DEFAULT
    det = camera_detector(detector, sc)
    hdr = _checked_input(image, det, integration_time_s, o.allow_band_mismatch)
    cam = CameraModel.for_header(hdr, det, integration_time_s, sc, o.optics, o.readout, o.motion)
    dlam, os_, dx = hdr.bin_widths_nm, hdr.oversampling, hdr.image_plane_pixel_m
    pitch = hdr.fpa_pixel_pitch_m if hdr.fpa_pixel_pitch_m is not None else sc.pixel_pitch_m
    s_img = cam.image_distance_m
    K, H, W = image.radiance.shape
    sig = None
    if o.fast and not o.full_frame:
        S, ph, irr = fpa_signal_crop(image, cam, o.alignment, o.thesis_pixel_mtf, pitch)
    elif o.fast:
        S, Ebn = fpa_signal_fast(image, cam, o.alignment, o.thesis_pixel_mtf, pitch)
    else:
        sig, Eb = fpa_signal(image.radiance, image.wavelength_m, dlam, dx, os_, det, integration_time_s, cam.optics,
                             s_img, o.alignment, o.thesis_pixel_mtf, pitch, background=background_radiance(image))
        S = np.asarray(sig, np.float64)
        Ebn = np.asarray(Eb.array, np.float64).reshape(K, H, W)
    if not (o.fast and not o.full_frame):
        irr = np.tensordot(dlam, Ebn, axes=1)
        q = cam.photon_rate(image.wavelength_m, dlam, dx)[:, None, None]  # photons/s per (W/(m^2 nm)) per bin
        ph = fpa_sum((Ebn * q).sum(axis=0), os_, o.alignment)  # photon flux per FPA pixel [photons/s] (eq. 3.32)
    nz = cam.noise(S, o.table_cutoffs)
    noise = {k: (np.full(S.shape, float(v)) if np.ndim(v) == 0 else np.asarray(v, float)) for k, v in nz.items()
             if k in NOISE_NAMES or k == "total"}
    snr = S / noise["total"]
    dark_mean = nz["dark_current_e_s"] * integration_time_s
    frame, saturated = cam.frame(S, noise, dark_mean, o.seed)
    real = _real_array(cam, hdr, S, noise, dark_mean, o) if cam.digital is not None else {}
    if real:
        frame, saturated = real.pop("electrons"), real.pop("saturated")
    radiance = _apparent_radiance(cam, image, irr, o.alignment) if o.output_level == "radiance" else None
    header = CameraHeader(band=hdr.band or "", detector=det.name, integration_time_s=float(integration_time_s),
                          cutoff_m=float(det.cutoff_m()), alignment=o.alignment, s_img_m=float(s_img),
                          dark_current_e_s=float(nz["dark_current_e_s"]), thesis_pixel_mtf=bool(o.thesis_pixel_mtf),
                          table_cutoffs=bool(o.table_cutoffs), full_well_e=float(sc.full_well_e),
                          saturated_pixels=int(np.count_nonzero(saturated)), **_readout_header(cam, o, real),
                          **_motion_header(cam))
    return CameraResult(irr, ph, S, noise, snr, frame, header, sig, saturated, o.output_level, apparent_radiance=radiance,
                        **real)


def _real_array(cam: CameraModel, hdr: RenderHeader, S, noise: dict, dark_mean, o: CameraOptions) -> dict:
    """A real array's frames: the raw codes, the NUC (from two blackbody views through the same camera) and its
    bad-pixel replacement, the codes after it, the 8-bit display; the sense-node electrons and the saturation."""
    fp = cam.fixed_pattern(S.shape)
    dn_raw, electrons, saturated = cam.digital_frame(S, noise, dark_mean, o.seed, fp)
    table, dn = None, dn_raw
    if cam.readout.nuc_temperatures_k is not None:
        table = calibrated(cam, hdr.band_m, S.shape, o.seed, fp)
        dn = np.clip(np.rint(table.apply(dn_raw)), 0, cam.digital.max_dn)
    return {"electrons": electrons, "saturated": saturated, "dn_raw": dn_raw, "dn": dn,
            "display": agc(dn, o.agc), "fixed_pattern": fp, "nuc": table}


def _readout_header(cam: CameraModel, o: CameraOptions, real: dict) -> dict:
    """The camera header's fields of the output level and the readout (none for the ideal array's electrons)."""
    out = {"output_level": o.output_level}
    ro = cam.digital
    if ro is not None:
        spec = cam.readout
        out.update(adc_bits=int(spec.adc_bits), dn_per_e=float(ro.dn_per_e),
                   readout=";".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                                    for k, v in spec.as_attrs().items()))
        if real.get("nuc") is not None:
            out.update(nuc_temperatures_k=f"{real['nuc'].t1_k:g},{real['nuc'].t2_k:g}",
                       bad_pixels=int(np.count_nonzero(real["nuc"].bad)))
    return out


def _motion_header(cam: CameraModel) -> dict:
    """The camera header's fields of the line of sight's motion (none for a still one): its parameters as
    ``name=value;...`` text, the smear's length on the focal plane [m] and the within-exposure jitter's rms [rad]."""
    mo = cam.motion
    if mo is None or not (mo.moves or mo.row_time_s):
        return {}
    f, tau = cam.optics.focal_length_m, cam.integration_time_s
    ax, ay = temporal.smear_vector_m(mo, f, tau)
    return {"motion": ";".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in mo.as_attrs().items()),
            "smear_m": float(np.hypot(ax, ay)), "jitter_within_rad": temporal.within_sigma_m(mo, f, tau) / f}


def _apparent_radiance(cam: CameraModel, image, irr: np.ndarray, alignment: str) -> np.ndarray:
    """The blurred band radiance each FPA pixel saw [W m-2 sr-1]: the band-integrated image-plane irradiance averaged
    over the pixel, over the optics' image gain (its bin-width-weighted mean over the band)."""
    h = image.header
    w = np.asarray(h.bin_widths_nm, float)
    gain = float(np.sum(w * cam.image_gain(image.wavelength_m)) / np.sum(w))
    os_ = int(round(h.oversampling))
    return fpa_sum(np.asarray(irr, np.float64), h.oversampling, alignment) / (os_ * os_) / gain
