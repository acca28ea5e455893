"""The thesis' SNR study (chapter IV, Tables 4.3-4.15), reconciled (study stage: camera -> study).

264 configurations: (rho_spec, rho_diff) on a 0.1 grid with rho_spec + rho_diff <= 1 (66 pairs,
eps = 1 - rho_spec - rho_diff, b = 0), two bands (InSb 3.4-4.2 um, HgCdTe 8.5-12 um) and two
integration times (0.125, 1 ms).

**Linear reuse.**  At b = 0 the at-aperture radiance is affine in the reflectivities,

    L = eps L_emis,1 + rho_d L_diff,1 + rho_s L_spec,1 + L_path,

with L_emis,1 the emission layer per unit emissivity and so on (each already x tau_atm); MTFs and
pixel sums are linear, and the integration time multiplies the signal.  So each band is rendered
once (at rho_s = 0.2, rho_d = 0.3, all three layers non-zero) and each component is blurred and
summed to FPA pixels once, per wavelength bin; a configuration is then a weighted sum of four
(K, 256, 256) arrays and its noise terms.  :func:`verify` checks this against independent full
simulations (render at that configuration + :func:`mitsuba_ir.camera.run_camera`).

**Thesis switches** (:class:`mitsuba_ir.config.scenario.ThesisSwitches`) act where they belong:
``flat_target`` is a second render (the thesis' flat plane, its reflection layers relit as the
vertical side wall the thesis' lighting assumes, :meth:`Study.lighting_factors`); ``thesis_tau_atm`` scales the target
layers by 0.64/0.618 (MWIR), 0.54/0.617 (LWIR) -- exact, since tau multiplies them; ``band_weights``
scales the diffuse and specular layers per bin by the ratio of the thesis' eq. 3.24 / 28.4 deg
profile to the exact irradiance / mirror-direction radiance for the named pixels' surface
orientation (exact for a surface of one orientation: the side wall, or the flat plane);
``pixel_mtf`` blurs with MTF_det x MTF_samp as well; ``table_cutoffs`` changes the dark current.

Units: SNR dimensionless, signal and noise in electrons, times in s.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.fft as sfft
from scipy.optimize import brentq

from mitsuba_ir.camera import mtf as M
from mitsuba_ir.camera.fftconv import support_padding as _support_padding
from mitsuba_ir.camera.model import CameraModel
from mitsuba_ir.camera.noise import NOISE_NAMES
from mitsuba_ir.camera.pipeline import (
    background_radiance,
    fpa_layout,
    fpa_sum,
    kept_band,
    pruned_spectrum,
    run_camera,
    source_window,
)
from mitsuba_ir.camera.pixels import NamedPixel, named_pixels
from mitsuba_ir.config.scenario import BAND_DETECTOR, DEFAULT, THESIS_TAU_ATM, Scenario, ThesisSwitches
from mitsuba_ir.io import lowtran7
from mitsuba_ir.io.spectral_exr import read
from mitsuba_ir.physics import analytic
from mitsuba_ir.physics import atmosphere as atm_mod
from mitsuba_ir.physics.bins import Bins
from mitsuba_ir.physics.lowtran7 import Lowtran7Error
from mitsuba_ir.physics.sun import thesis_noon
from mitsuba_ir.render.core import render_scene, reuse_traces
from mitsuba_ir.scene.builder import PROFILE_ZENITH_DEG, write_flat_scene
from mitsuba_ir.scene.shipped import path as scene_path

RHO_STEPS = np.round(np.arange(11) * 0.1, 10)
BASE_RHO = (0.2, 0.3)  # (rho_spec, rho_diff) of the one render per band
STUDY_BANDS = tuple(BAND_DETECTOR.items())
PIXELS = ("hot spot", "body", "background")
COMPONENTS = ("path", "emission", "diffuse", "specular")


def study_configurations():
    """The 66 (rho_spec, rho_diff) pairs with rho_spec + rho_diff <= 1, as the thesis' tables.

    Returns
    -------
    list of tuple of float
        (rho_spec, rho_diff) [1].
    """
    return [(float(rs), float(rd)) for rd in RHO_STEPS for rs in RHO_STEPS if rs + rd <= 1 + 1e-9]


class StudyError(ValueError):
    """Bad study input (one line)."""


# --------------------------------------------------------------------------- thesis data
def thesis_data() -> dict:
    """The thesis' Tables 4.3-4.15 as stored in ``mitsuba_ir/data/thesis_tables.json``.

    Returns
    -------
    dict
    """
    p = Path(__file__).with_name("data") / "thesis_tables.json"
    return json.loads(p.read_text())


def thesis_table(band: str, integration_time_s: float, pixel: str) -> tuple[str, np.ndarray]:
    """(table number, 11 x 11 array [rho_diff row, rho_spec col], NaN where rho_s + rho_d > 1).

    Parameters
    ----------
    band : {"mwir", "lwir"}
        The band.
    integration_time_s : float
        Integration time [s].
    pixel : str
        A named pixel.

    Returns
    -------
    number : str
        The table's number.
    snr : ndarray, shape (11, 11)
        [1].
    """
    d = thesis_data()
    for num, t in d["tables"].items():
        if t["band"] == band and abs(t["integration_time_s"] - integration_time_s) < 1e-12 and t["pixel"] == pixel:
            a = np.full((11, 11), np.nan)
            for i, row in enumerate(t["snr"]):
                a[i, :len(row)] = row
            return num, a
    raise KeyError((band, integration_time_s, pixel))


# --------------------------------------------------------------------------- renders
@dataclass
class BandRender:
    """One band's rendered components (SI; radiance W/(m^2 sr nm), per unit reflectivity)."""

    band: str
    geometry: str  # "cylinder" or "flat"
    image: object  # SpectralImage at BASE_RHO
    units: dict  # component -> UnitLayer: radiance per unit eps / rho_d / rho_s on its bounding box
    background: np.ndarray  # (K,) uniform radiance removed before blurring
    seconds: float = 0.0
    #: component -> (K,) radiance per unit coverage: the components that are ``coverage[name][k] * A`` (+ the
    #: background for "path"), blurred as one image of A (:func:`coverage_coefficients`)
    coverage: dict = field(default_factory=dict)

    def at(self, name: str, row: int, col: int) -> np.ndarray:
        """One component's per-unit radiance at a render pixel, whether a layer of its own or a coverage
        component (the path with its background).

        Parameters
        ----------
        name : {"path", "emission", "diffuse", "specular"}
            The component.
        row, col : int
            The render pixel [px].

        Returns
        -------
        ndarray, shape (K,)
            [W m-2 sr-1 nm-1].
        """
        if name in self.units:
            return self.units[name].at(row, col)
        a = float(self.image.extra["A"][row, col])
        return self.coverage[name] * a + (self.background if name == "path" else 0.0)


@dataclass(frozen=True)
class UnitLayer:
    """A component's per-unit radiance on its bounding box, zero outside it: the render's layer there divided by the
    render's reflectivity (or emissivity), never made on the whole frame."""

    box: tuple  # (y0, y1, x0, x1) [px]
    data: np.ndarray  # (K, y1 - y0, x1 - x0) float32 [W m-2 sr-1 nm-1 per unit eps / rho_d / rho_s]
    shape: tuple  # the frame's (H, W) [px]

    def at(self, row: int, col: int) -> np.ndarray:
        """The radiance at a frame pixel.

        Parameters
        ----------
        row, col : int
            The pixel [px].

        Returns
        -------
        ndarray, shape (K,)
            float64 [W m-2 sr-1 nm-1].
        """
        y0, y1, x0, x1 = self.box
        if y0 <= row < y1 and x0 <= col < x1:
            return np.asarray(self.data[:, row - y0, col - x0], np.float64)
        return np.zeros(self.data.shape[0])

    def full(self) -> np.ndarray:
        """The layer on the whole frame.

        Returns
        -------
        ndarray, shape (K, H, W)
            float32 [W m-2 sr-1 nm-1].
        """
        y0, y1, x0, x1 = self.box
        out = np.zeros((self.data.shape[0], *self.shape), np.float32)
        out[:, y0:y1, x0:x1] = self.data
        return out


def unit_layer(image, name: str, scale: float) -> UnitLayer:
    """Layer ``name`` of a render divided by ``scale`` (float32, as the EXR), on the bounding box of its nonzero
    pixels: read from the layer's windows where it has them (:meth:`~mitsuba_ir.io.spectral_exr._Layers.region`).

    Parameters
    ----------
    image : SpectralImage
        The render.
    name : str
        The layer.
    scale : float
        The render's reflectivity or emissivity for it [1].

    Returns
    -------
    UnitLayer
    """
    L = image.layers
    K, H, W = image.shape
    box = L.box(name) if hasattr(L, "box") else None
    if box is None:
        cube = np.asarray(L[name], np.float32)
        y0, y1, x0, x1 = source_window(cube != 0)
        data = cube[:, y0:y1, x0:x1]
    else:
        b0, b1, c0, c1 = box
        data = L.region(name, slice(b0, b1), slice(c0, c1))
        y0, y1, x0, x1 = source_window(data != 0)
        data = data[:, y0:y1, x0:x1]
        y0, y1, x0, x1 = y0 + b0, y1 + b0, x0 + c0, x1 + c0
    return UnitLayer((y0, y1, x0, x1), data / np.float32(scale), (H, W))


def unit_components(image, base_rho=BASE_RHO) -> dict:
    """Split a render made at ``base_rho`` into per-unit layers (see module docstring), each on its bounding box
    (:class:`UnitLayer`); a reflection component whose reflectivity is 0 in the render is left out, and the path,
    ``A L_p,target + (1 - A) L_p,space``, is not a layer (:func:`coverage_coefficients`).

    Parameters
    ----------
    image : SpectralImage
        The render.
    base_rho : tuple of float
        Its (rho_spec, rho_diff) [1].

    Returns
    -------
    dict of str to UnitLayer
        Per-unit layers [W m-2 sr-1 nm-1].
    """
    rs, rd = base_rho
    out = {"emission": unit_layer(image, "emission", 1.0 - rs - rd)}
    if rd > 0:
        out["diffuse"] = unit_layer(image, "diffuse", rd)
    if rs > 0:
        out["specular"] = unit_layer(image, "specular", rs)
    return out


def flat_reflection_units(image, sc: Scenario = DEFAULT) -> dict:
    """Closed-form reflection layers of the flat target plane, per unit rho_d and rho_s [W/(m^2 sr nm)]:
    a plane of one orientation under a sky that depends on zenith angle only reflects
    rho_d tau E(n)/pi and rho_s tau L(mirror) (b = 0; the glossy lobe's e = 0.0042 averages L over
    ~0.2 deg, where it is flat), times the pixel's coverage A.  E from :func:`mitsuba_ir.physics.analytic.irradiance`
    (which the cylinder's renders match to 1e-3, tests/system/test_render_vs_analytic.py); the plane faces the
    observer, normal 90 + el deg from the zenith.  Bin means over the render's own responses.

    Parameters
    ----------
    image : SpectralImage
        The flat target's render.
    sc : Scenario
        The scenario.

    Returns
    -------
    dict of str to ndarray
        [W m-2 sr-1 nm-1].
    """
    e, l_ = flat_reflection_coefficients(image, sc)
    A = np.asarray(image.extra["A"], np.float32)[None]
    return {"diffuse": e.astype(np.float32)[:, None, None] * A, "specular": l_.astype(np.float32)[:, None, None] * A}


def flat_reflection_coefficients(image, sc: Scenario = DEFAULT) -> tuple[np.ndarray, np.ndarray]:
    """The flat plane's reflected radiance per unit coverage, rho_d and rho_s (:func:`flat_reflection_units` is
    these times the coverage A).

    Parameters
    ----------
    image : SpectralImage
        The flat target's render.
    sc : Scenario
        The scenario.

    Returns
    -------
    diffuse, specular : ndarray, shape (K,)
        [W m-2 sr-1 nm-1].
    """
    h = image.header
    atm = atm_mod.default()
    zi = list(atm.incident_zenith_deg)
    B = Bins(h.band_lo_m, h.band_hi_m, len(image.wavelength_m))
    n_zen = 90.0 + sc.elevation_deg
    mirror = analytic.specular_zenith_deg(sc.elevation_deg, n_zen)
    prof = lambda lam: np.stack([atm.incident_radiance(lam, zi.index(z)) for z in PROFILE_ZENITH_DEG])  # noqa: E731
    tau = atm.transmittance
    e = B.mean(lambda lam: atm_mod.per_nm(analytic.irradiance(PROFILE_ZENITH_DEG, prof(lam), n_zen) * tau(lam)) / math.pi)
    l_ = B.mean(lambda lam: atm_mod.per_nm(analytic.profile_at(mirror, PROFILE_ZENITH_DEG, prof(lam))[0] * tau(lam)))
    return np.asarray(e, np.float64), np.asarray(l_, np.float64)


def coverage_coefficients(image, geometry: str, sc: Scenario = DEFAULT) -> dict:
    """The components that are a per-bin radiance times the pixel's coverage A (plus, for the path, the uniform
    background): the path, ``A L_p,target + (1 - A) L_p,space`` = L_p,space + A (L_p,target - L_p,space); on the
    flat plane also its closed-form reflections (:func:`flat_reflection_coefficients`).  The camera is linear, so
    such a component's blurred FPA rates are its coefficient times those of A: one image blurred for all of them.

    Parameters
    ----------
    image : SpectralImage
        The render.
    geometry : {"cylinder", "flat"}
        The target.
    sc : Scenario
        The scenario.

    Returns
    -------
    dict of str to ndarray
        Per bin [W m-2 sr-1 nm-1 per unit coverage].
    """
    h = image.header
    out = {"path": np.asarray(h.path_radiance_target, np.float64) - np.asarray(h.path_radiance_space, np.float64)}
    if geometry == "flat":
        out["diffuse"], out["specular"] = flat_reflection_coefficients(image, sc)
    return out


def render_band(band: str, geometry: str, workdir: Path, sc: Scenario = DEFAULT, spp=None, bins=16,
                film_size=None, progress=None, seed: int = 0) -> BandRender:
    # size: the study's render settings for one band and geometry, passed through to render_scene
    """Render (or reuse from ``workdir``) one band's scene: the cylinder at BASE_RHO; the flat plane
    at eps = 1 (emission and coverage passes only), its reflection layers in closed form
    (:func:`flat_reflection_units`).

    Parameters
    ----------
    band : {"mwir", "lwir"}
        The band.
    geometry : {"cylinder", "flat"}
        The target.
    workdir : Path
        The render cache.
    sc : Scenario
        The scenario.
    spp : int, optional
        [1].
    bins : int
        [1].
    film_size : int, optional
        [px].
    progress : callable, optional
        ``progress(advance, description)``.
    seed : int
        The render's seed.

    Returns
    -------
    BandRender
    """
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    tag = f"{band}_{geometry}{'_eps1' if geometry == 'flat' else ''}_spp{spp or 'scene'}_bins{bins}_fs{film_size or 'scene'}_seed{seed}_cf"
    exr = workdir / f"render_{tag}.exr"
    t0 = time.perf_counter()
    if exr.is_file():
        img = read(exr)
        for _ in range(1 + 3 * bins):
            if progress:
                progress(1, f"{band} {geometry}: cached render")
    else:
        xml = write_flat_scene(workdir / "flat", band, sc) if geometry == "flat" else scene_path(f"detec_{band}.xml")
        ov = {"rho_spec": 0.0, "rho_diff": 0.0} if geometry == "flat" else \
            {"rho_spec": BASE_RHO[0], "rho_diff": BASE_RHO[1]}
        if film_size:
            ov["film_size"] = int(film_size)
        res = render_scene(xml, None, ov, spp=spp, bins=bins, seed=seed, **STUDY_RENDER,
                           progress=(lambda n, d: progress(n, f"{band} {geometry}: {d}")) if progress else None)
        img = res.image
        img.write(exr, compression="zstd")  # the cache is read back by the study alone

    # the flat plane's reflections are in closed form, coefficients of its coverage (flat_reflection_units)
    cov = coverage_coefficients(img, geometry, sc)
    units = unit_components(img, (0.0, 0.0) if geometry == "flat" else BASE_RHO)
    return BandRender(band, geometry, img, units, background_radiance(img), time.perf_counter() - t0, cov)


# --------------------------------------------------------------------------- camera on components
def _blur_rates(br: BandRender, camera, alignment: str, pad: tuple) -> dict:
    """{pixel_mtf: {component: (K, nh, nw) photons/s per FPA pixel per bin}} (eqs. 3.14-3.32, before QE), for
    pixel_mtf False and True (the thesis' MTF_det x MTF_samp), on the camera's own route
    (:func:`~mitsuba_ir.camera.pipeline.fpa_signal_crop`): the optics pass nothing above 1/(lambda_min F#), so each
    component's padded spectrum is needed only on that band (:func:`~mitsuba_ir.camera.pipeline.kept_band`), from
    the FFTs of its bounding box (:func:`~mitsuba_ir.camera.pipeline.pruned_spectrum`); the FPA sums from the band
    (:func:`blurred_fpa_sum`).  One bin at a time; the coverage's components (:attr:`BandRender.coverage`) as their
    coefficients times the blurred A.  float32 FFTs: 2e-7 of the image peak (measured against float64)."""
    img = br.image
    lam = np.asarray(img.wavelength_m, float)
    h = img.header
    os_ = h.oversampling
    K, H, W = img.shape
    _, _, nh, nw = fpa_layout((H, W), os_, alignment)
    gq = camera.image_gain(lam) * camera.photon_rate(lam, h.bin_widths_nm, h.image_plane_pixel_m)
    ky, my, mx, fx, fy = kept_band(pad, h.image_plane_pixel_m, 1.0 / (float(lam.min()) * camera.optics.f_number))
    mtf = camera.mtf(lam, fx, fy)  # (K, len(ky), mx + 1): the optics' band only
    pix = M.detector_mtf(fx, fy, h.fpa_pixel_pitch_m) * M.sampling_mtf(fx, fy, h.fpa_pixel_pitch_m)
    out = {v: {name: np.zeros((K, nh, nw)) for name in (*br.coverage, *br.units)} for v in (False, True)}

    def fpa(spec):  # one bin's kept band -> its FPA sums (os^2 float32 values each: 1e-7)
        return blurred_fpa_sum(spec[None], pad, (H, W), os_, alignment, rows=ky)[0]

    A = np.asarray(img.extra["A"], np.float32)
    (y0, y1, x0, x1) = source_window(A[None] != 0)
    spec_a = pruned_spectrum(A[y0:y1, x0:x1], y0, x0, pad, my, mx) if br.coverage and y1 > y0 else None
    for k in range(K):
        g = np.float32(gq[k])
        m32 = {False: mtf[k].astype(np.float32), True: (mtf[k] * pix).astype(np.float32)}
        for name, u in br.units.items():
            y0, y1, x0, x1 = u.box
            if y1 > y0:
                spec = pruned_spectrum(u.data[k] * g, y0, x0, pad, my, mx)
                for v, m in m32.items():
                    out[v][name][k] = fpa(spec * m)
        if spec_a is not None:  # the coverage's components: coefficient x the blurred A
            for v, m in m32.items():
                a = fpa(spec_a * (m * g)).astype(np.float64)
                for name, c in br.coverage.items():
                    out[v][name][k] = c[k] * a
        for v in out:  # the uniform part (os^2 render pixels each)
            out[v]["path"][k] += gq[k] * float(br.background[k]) * round(os_) ** 2
    return out


def blurred_fpa_sum(spec, pad: tuple, shape: tuple, oversampling: float, alignment: str, rows=None) -> np.ndarray:
    """``fpa_sum(irfft2(spec, s=pad)[:, :H, :W], oversampling, alignment)`` with the FPA's sum along the rows
    taken in the spectrum: the os rows of an FPA pixel summed and every os-th kept is, on the periodic grid of
    ``pad``, the spectrum times sum_a exp(2 pi i u a / Py) (and the grid's shift) folded os times, so the inverse
    transform along the rows has Py / os points and the one along the columns runs over nh rows instead of H
    (exact: the same periodic convolution; needs Py divisible by os, else the plain route).  With ``rows``, ``spec``
    is a band of the spectrum (:func:`~mitsuba_ir.camera.pipeline.kept_band`): those rows and its first columns,
    zero elsewhere.

    Parameters
    ----------
    spec : ndarray, shape (K, Py, Px // 2 + 1), or (K, len(rows), n) with ``rows``
        The blurred image's rfft2 [unit x px^2].
    pad : tuple of int
        (Py, Px) [px].
    shape : tuple of int
        The render's (H, W) [px].
    oversampling : float
        Render pixels per FPA pixel [1].
    alignment : str
        As in :func:`mitsuba_ir.camera.pipeline.fpa_layout`.
    rows : ndarray of int, optional
        The rows of the spectrum ``spec`` holds (FFT order), the rest zero.

    Returns
    -------
    ndarray, shape (K, nh, nw)
        Per FPA pixel [unit of the image].
    """
    os_, shift, nh, nw = fpa_layout(shape, oversampling, alignment)
    Py, Px = pad
    if rows is not None:  # the band back on the padded grid's rows (its columns beyond n are zeros to irfft)
        full = np.zeros((spec.shape[0], Py, spec.shape[2]), spec.dtype)
        full[:, rows] = spec
        spec = full
    if Py % os_:
        return fpa_sum(sfft.irfft2(spec, s=pad, axes=(1, 2), workers=-1)[:, :shape[0], :shape[1]], oversampling,
                       alignment)
    u = np.arange(Py)
    taps = np.exp(2j * np.pi * np.outer(np.arange(os_) + shift, u) / Py).sum(axis=0) / os_
    folded = (spec * taps.astype(spec.dtype)[None, :, None]).reshape(spec.shape[0], os_, Py // os_, -1).sum(axis=1)
    rows_ = sfft.ifft(folded, axis=1, workers=-1)[:, :nh]
    cols = sfft.irfft(rows_, n=Px, axis=2, workers=-1)[:, :, shift:shift + nw * os_]
    return cols.reshape(cols.shape[0], nh, nw, os_).sum(axis=-1)


def fold_padding(pad: tuple, oversampling: float) -> tuple:
    """``pad`` with its rows raised to the next fast FFT length divisible by the oversampling (for
    :func:`blurred_fpa_sum`; a larger periodic grid only moves the wrapped copies further away).

    Parameters
    ----------
    pad : tuple of int
        (Py, Px) [px].
    oversampling : float
        [1].

    Returns
    -------
    tuple of int
    """
    os_ = max(int(round(oversampling)), 1)
    py = int(pad[0])
    while py % os_ or sfft.next_fast_len(py, real=True) != py:
        py += 1
    return py, int(pad[1])


@dataclass
class ModeResult:
    """SNR study in one mode: arrays over (band, tau, rho) at the named pixels."""

    switches: ThesisSwitches
    rows: list  # dicts: band, detector, integration_time_s, rho_spec, rho_diff, pixel, snr, signal_e, noise...
    pixels: dict  # band -> {name: NamedPixel}
    maps: dict = field(default_factory=dict)  # (band, tau) -> SNR map at the figure configuration

    def table(self, band, integration_time_s, pixel) -> np.ndarray:
        """One table of the thesis in this mode: the SNR grid of a band, integration time and named pixel, NaN where
        rho_spec + rho_diff > 1.

        Parameters
        ----------
        band : {"mwir", "lwir"}
            The band.
        integration_time_s : float
            [s].
        pixel : str
            A named pixel.

        Returns
        -------
        ndarray, shape (11, 11)
            SNR [1].
        """
        a = np.full((11, 11), np.nan)
        for r in self.rows:
            if r["band"] == band and abs(r["integration_time_s"] - integration_time_s) < 1e-12 and r["pixel"] == pixel:
                a[int(round(r["rho_diff"] * 10)), int(round(r["rho_spec"] * 10))] = r["snr"]
        return a


def sky_lighting(atm, B, elevation_deg: float, n_zen: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-bin tau-weighted (irradiance, mirror radiance) of the banded sky of ``atm`` on a surface whose normal is
    ``n_zen`` [deg] from the zenith, seen from ``elevation_deg`` below: bin means over ``B`` of
    E(n) tau and L(mirror direction) tau (:mod:`mitsuba_ir.physics.analytic`).

    Parameters
    ----------
    atm : Atmosphere
        The atmosphere.
    B : Bins
        The bins.
    elevation_deg : float
        The observer's elevation [deg].
    n_zen : float
        The normal's zenith [deg].

    Returns
    -------
    irradiance : ndarray
        [W m-2 nm-1].
    mirror_radiance : ndarray
        [W m-2 sr-1 nm-1].
    """
    zi = list(atm.incident_zenith_deg)
    mirror = analytic.specular_zenith_deg(elevation_deg, n_zen)

    def prof(lam):
        return np.stack([atm.incident_radiance(lam, zi.index(z)) for z in PROFILE_ZENITH_DEG])

    e = B.mean(lambda lam: analytic.irradiance(PROFILE_ZENITH_DEG, prof(lam), n_zen) * atm.transmittance(lam))
    lm = B.mean(lambda lam: analytic.profile_at(mirror, PROFILE_ZENITH_DEG, prof(lam))[0] * atm.transmittance(lam))
    return e, lm


class Study:
    """Renders once per band and geometry, blurs once per component and MTF switch, then evaluates
    any :class:`ThesisSwitches` mode for all 264 configurations."""

    def __init__(self, workdir, sc: Scenario = DEFAULT, spp=None, bins: int = 16, film_size=None,
                 alignment: str = "edge_center", progress=None):
        # STUDY_SPP unless given, with the closed-form layers (STUDY_RENDER): the single render's default route
        spp = STUDY_SPP if spp is None else spp
        self.workdir, self.sc, self.spp, self.bins, self.film_size = Path(workdir), sc, spp, bins, film_size
        self.alignment, self.progress = alignment, progress
        self._renders, self._rates, self._solar, self._lighting, self._pixels = {}, {}, {}, {}, {}
        self.optics = sc.optics()

    def render(self, band, geometry) -> BandRender:
        """One band and geometry's render and its per-unit components, rendered once and kept (:func:`render_band`).

        Parameters
        ----------
        band : {"mwir", "lwir"}
            The band.
        geometry : {"cylinder", "flat"}
            The target.

        Returns
        -------
        BandRender
        """
        key = (band, geometry)
        if key not in self._renders:
            self._renders[key] = render_band(band, geometry, self.workdir, self.sc, self.spp, self.bins,
                                             self.film_size, self.progress)
        return self._renders[key]

    def rates(self, band, geometry, pixel_mtf) -> dict:
        """Per-component, per-bin FPA photon rates (cached; both pixel-MTF variants at once).

        Parameters
        ----------
        band : {"mwir", "lwir"}
            The band.
        geometry : {"cylinder", "flat"}
            The target.
        pixel_mtf : bool
            With the pixel MTFs.

        Returns
        -------
        dict of str to ndarray
            Per component [e- s-1] per FPA pixel and bin.
        """
        key = (band, geometry)
        if key not in self._rates:
            br = self.render(band, geometry)
            h = br.image.header
            pad = fold_padding(_support_padding(br.image), h.oversampling)
            cam = CameraModel.for_header(h, BAND_DETECTOR[band], scenario=self.sc, optics=self.optics)
            self._rates[key] = _blur_rates(br, cam, self.alignment, pad)
            if self.progress:
                self.progress(1, f"{band} {geometry}: camera")
        return self._rates[key][pixel_mtf]

    # -- switch factors ---------------------------------------------------------------
    def tau_scale(self, band) -> float:
        """thesis band mean / ours of tau_atm (section 4.1).

        Parameters
        ----------
        band : {"mwir", "lwir"}
            The band.

        Returns
        -------
        float
            [1].
        """
        b = self.sc.bands[band]
        return THESIS_TAU_ATM[band] / atm_mod.default().band_mean("tau", b.lo_m, b.hi_m)

    def lighting_factors(self, band, geometry, thesis_weights: bool) -> tuple[np.ndarray, np.ndarray]:
        """Per-bin (diffuse, specular) factors on the rendered reflection layers.

        The flat plane faces the observer (normal 151.65 deg from the zenith, towards the earth), but the
        thesis lights its plane as the missile's vertical side wall (its specular term is the 28.4 deg sky
        profile, section 3.2.6): on the flat geometry the layers are relit by E(90 deg)/E(151.65 deg) and
        L(mirror of a vertical wall)/L(151.65 deg).  With ``thesis_weights`` the vertical wall's exact
        irradiance is then replaced by eq. 3.24's and its mirror radiance by the 28.4 deg profile.  All
        are tau-weighted bin means; exact for a surface of one orientation.

        Parameters
        ----------
        band : {"mwir", "lwir"}
            The band.
        geometry : {"cylinder", "flat"}
            The target.
        thesis_weights : bool
            The eq. 3.24 weights.

        Returns
        -------
        diffuse, specular : ndarray
            Per bin [1].
        """
        key = (band, geometry, bool(thesis_weights))
        if key not in self._lighting:  # every evaluation of a mode asks (the path diagnostic's root finds ~30 times)
            self._lighting[key] = self._lighting_factors(band, geometry, thesis_weights)
        return self._lighting[key]

    def _lighting_factors(self, band, geometry, thesis_weights: bool) -> tuple[np.ndarray, np.ndarray]:
        atm = atm_mod.default()
        b = self.sc.bands[band]
        B = Bins(b.lo_m, b.hi_m, self.bins)
        el = self.sc.elevation_deg
        zi = list(atm.incident_zenith_deg)
        five = [zi.index(z) for z in (0.0, 45.0, 90.0, 135.0, 180.0)]
        tau = atm.transmittance
        e_wall, l_wall = sky_lighting(atm, B, el, 90.0)
        fd, fs = np.ones(self.bins), np.ones(self.bins)
        if geometry == "flat":
            e_face, l_face = sky_lighting(atm, B, el, 90.0 + el)
            fd, fs = e_wall / e_face, l_wall / l_face
        if thesis_weights:
            e_th = B.mean(lambda lam: analytic.thesis_background_irradiance(
                np.stack([atm.incident_radiance(lam, k) for k in five])) * tau(lam))
            l_th = B.mean(lambda lam: atm.incident_radiance(lam, zi.index(28.4)) * tau(lam))
            fd, fs = fd * e_th / e_wall, fs * l_th / l_wall
        return fd, fs

    def solar_factors(self, band) -> dict:
        """Per-bin factors that add LOWTRAN7's solar single scattering at the thesis' stated noon
        (:func:`mitsuba_ir.physics.sun.thesis_noon`) to the thermal-only atmosphere: ``path`` = 1 + the solar part
        of the path radiance to space over its thermal part (applied to the path component: the path to the
        target differs from it by < 0.2 %, so the error of one factor for both is below 1e-3 of the solar part),
        ``diffuse`` and ``specular`` = the sky's irradiance on the lit surface (its mirror radiance) with the
        scattered sunlight over without (azimuthal-mean sky; the direct sun is not included). Raises
        :class:`~mitsuba_ir.physics.lowtran7.Lowtran7Error` where LOWTRAN7 is not built.

        Parameters
        ----------
        band : {"mwir", "lwir"}
            The band.

        Returns
        -------
        dict
            Per-bin factors [1].
        """
        if band in self._solar:
            return self._solar[band]
        noon = lowtran7.engagement(sun=thesis_noon())
        dry = noon.without_solar_scattering()
        b = self.sc.bands[band]
        B = Bins(b.lo_m, b.hi_m, self.bins)
        # the lit surface: the side wall (the thesis lights its plane as that wall, section 3.2.6)
        (e_n, l_n), (e_d, l_d) = (sky_lighting(a, B, self.sc.elevation_deg, 90.0) for a in (noon, dry))

        def ratio(to):
            return B.mean(lambda lam: noon.path_radiance(lam, to)) / B.mean(lambda lam: dry.path_radiance(lam, to))

        self._solar[band] = {"path": ratio("space"), "diffuse": e_n / e_d, "specular": l_n / l_d,
                             "path_target": ratio("target"),
                             "path_band": noon.band_mean("path_space", b.lo_m, b.hi_m) /
                             dry.band_mean("path_space", b.lo_m, b.hi_m)}
        return self._solar[band]

    # -- one mode ---------------------------------------------------------------------
    def evaluate(self, sw: ThesisSwitches, configs=None, taus=None, bands=STUDY_BANDS, maps_at=(0.2, 0.5),
                 path_scale: dict | None = None) -> ModeResult:
        """SNRs of ``configs`` (default: all 66) at ``taus`` in the mode ``sw``.  ``path_scale``
        ({band: factor} on the path-radiance component) is for :func:`path_radiance_diagnostic` only.

        Parameters
        ----------
        sw : ThesisSwitches
            The switches.
        configs : list of tuple, optional
            (rho_spec, rho_diff) [1].
        taus : sequence of float, optional
            [s].
        bands : tuple
            (band, detector) pairs.
        maps_at : tuple of float, optional
            The configuration whose SNR maps are kept [1].
        path_scale : dict, optional
            Path radiance scale per band [1].

        Returns
        -------
        ModeResult
        """
        configs = configs or study_configurations()
        taus = taus or self.sc.integration_times_s
        geometry = "flat" if sw.flat_target else "cylinder"
        rows, pix_all, maps = [], {}, {}
        for band, det_name in bands:
            br = self.render(band, geometry)
            R = self.rates(band, geometry, sw.pixel_mtf)
            cam = CameraModel.for_header(br.image.header, det_name, scenario=self.sc, optics=self.optics)
            eta = cam.detector.quantum_efficiency(br.image.wavelength_m)
            sol = self.solar_factors(band) if sw.solar_path_radiance else \
                {"path": 1.0, "diffuse": 1.0, "specular": 1.0}
            comp = {"path": np.tensordot(eta * sol["path"], R["path"], axes=1),  # e-/s per FPA pixel
                    "emission": np.tensordot(eta, R["emission"], axes=1)}
            if path_scale:
                comp["path"] = comp["path"] * path_scale.get(band, 1.0)
            fd, fs = self.lighting_factors(band, geometry, sw.band_weights)
            fd, fs = fd * sol["diffuse"], fs * sol["specular"]
            comp["diffuse"] = np.tensordot(eta * fd, R["diffuse"], axes=1)
            comp["specular"] = np.tensordot(eta * fs, R["specular"], axes=1)
            ts = self.tau_scale(band) if sw.thesis_tau_atm else 1.0
            if (band, geometry) not in self._pixels:
                self._pixels[(band, geometry)] = named_pixels(br.image, self.alignment, self.sc)
            pix = dict(self._pixels[(band, geometry)])  # the background pixel below is the mode's own
            if not sw.flat_target:  # our geometry: the background pixel is chosen by the system PSF
                pix["background"] = psf_background(pix, comp, self.sc)
            pix_all[band] = pix
            rows += _config_rows(band, det_name, cam, comp, pix, configs, taus, ts, sw.table_cutoffs, maps_at, maps)
        return ModeResult(sw, rows, pix_all, maps)


def _config_rows(band, det_name, cam, comp, pix, configs, taus, ts, table_cutoffs, maps_at, maps) -> list:
    # size: one table row per (integration time, configuration, named pixel), its seven noise terms as columns
    """The rows of :meth:`Study.evaluate` for one band: every configuration's signal at the named pixels as one
    (configurations, pixels) array per integration time (one noise evaluation each); the map configuration's SNR
    on the whole FPA into ``maps[(band, tau)]``."""
    names = list(pix)
    rr = np.array([pix[n].row for n in names])
    cc = np.array([pix[n].col for n in names])
    at = {k: v[rr, cc] for k, v in comp.items()}  # (n_pix,) e-/s
    rs = np.array([c[0] for c in configs], float)[:, None]
    rd = np.array([c[1] for c in configs], float)[:, None]
    eps = 1.0 - rs - rd
    rows = []
    for tau in taus:
        S = tau * (at["path"] + ts * (eps * at["emission"] + rd * at["diffuse"] + rs * at["specular"]))
        nz = {k: np.broadcast_to(v, S.shape) for k, v in cam.with_integration_time(tau).noise(S, table_cutoffs).items()}
        snr = S / nz["total"]
        frac = np.where(S > 0, 1.0 - tau * at["path"] / np.where(S > 0, S, 1.0), 0.0)
        for i, (c_rs, c_rd) in enumerate(configs):
            if maps_at is not None and abs(c_rs - maps_at[0]) < 1e-9 and abs(c_rd - maps_at[1]) < 1e-9:
                e = 1.0 - c_rs - c_rd
                full = tau * (comp["path"] + ts * (e * comp["emission"] + c_rd * comp["diffuse"] + c_rs * comp["specular"]))
                maps[(band, tau)] = full / cam.with_integration_time(tau).noise(full, table_cutoffs)["total"]
            for j, name in enumerate(names):
                row = {"band": band, "detector": det_name, "integration_time_s": tau, "rho_spec": c_rs,
                       "rho_diff": c_rd, "pixel": name, "row": int(rr[j]), "col": int(cc[j]),
                       "snr": float(snr[i, j]), "signal_e": float(S[i, j]), "noise_e": float(nz["total"][i, j]),
                       # the target's light (emitted and reflected, through the PSF) over the path's
                       "target_light_fraction": float(frac[i, j])}
                for k in NOISE_NAMES:
                    row[f"{k}_e"] = float(nz[k][i, j])
                rows.append(row)
    return rows


#: the most target light (any reflectivity, through the PSF) a clear-sky background pixel may hold, relative to
#: its path-radiance signal
CLEAR_SKY_FRACTION = 0.01


def psf_background(pix: dict, comp: dict, sc: Scenario = DEFAULT):
    """The clear-sky background pixel by the system PSF: on the diagonal of ``Scenario.background_offset_px`` from
    the hot spot, the first pixel (from the thesis' offset outwards) where the target's light through the optics,
    turbulence and detector -- the largest of its unit components (eps = 1 emission, rho_d = 1, rho_s = 1) -- is
    below :data:`CLEAR_SKY_FRACTION` of the path radiance's signal there. ``comp``: per-component FPA rates
    [e-/s] (:meth:`Study.evaluate`). The geometric rule (three Airy radii of coverage) ignores turbulence and the
    PSF's r^-3 wings: at the thesis' offset, 52 pixels from the spot, the wings add ~4 % at eps = 1.

    Parameters
    ----------
    pix : dict
        The named pixels.
    comp : dict
        The components' rates.
    sc : Scenario
        The scenario.

    Returns
    -------
    NamedPixel
    """
    bg, (hr, hc) = pix["background"], pix["hot spot"].rc
    dr_, dc = int(np.sign(bg.row - hr)) or -1, int(np.sign(bg.col - hc)) or -1
    path = comp["path"]
    n = path.shape[0]
    r, c, step = bg.row, bg.col, 0
    while 0 <= r < n and 0 <= c < n:
        light = max(float(comp[k][r, c]) for k in ("emission", "diffuse", "specular") if k in comp)
        if light < CLEAR_SKY_FRACTION * float(path[r, c]):
            note = (f"clear sky by the system PSF: the target's light (any reflectivity) < "
                    f"{CLEAR_SKY_FRACTION:.0%} of the path radiance's signal ({light / float(path[r, c]):.2%})")
            if step:
                note += f"; {step} px beyond the thesis' offset"
            return NamedPixel("background", r, c, note)
        r, c, step = r + dr_, c + dc, step + 1
    return bg  # no clear pixel on the diagonal: keep the geometric one (its target_light_fraction says how much)


# --------------------------------------------------------------------------- ledger
TABLES = [(band, det, tau, pixel) for pixel in PIXELS for band, det in STUDY_BANDS for tau in (1e-3, 0.125e-3)]


def table_ratio(ours: np.ndarray, thesis: np.ndarray) -> float:
    """Geometric mean over the table's cells of ours / thesis.

    Parameters
    ----------
    ours, thesis : ndarray
        SNR grids [1].

    Returns
    -------
    float
        [1].
    """
    m = np.isfinite(ours) & np.isfinite(thesis) & (thesis > 0)
    return float(np.exp(np.mean(np.log(ours[m] / thesis[m]))))


def ledger_modes(solar: bool | None = None) -> list[tuple[str, ThesisSwitches]]:
    """default, each switch added in turn (cumulative), then each switch alone; and, where LOWTRAN7 is built
    (``solar`` None: whether it is), the solar path radiance of the thesis' stated noon on top of all of them
    (``+solar_path_radiance``) and alone.

    Parameters
    ----------
    solar : bool, optional
        Include the solar modes (default: where LOWTRAN7 is built).

    Returns
    -------
    list of tuple
        (name, ThesisSwitches).
    """
    out = [("default", ThesisSwitches())]
    on = {}
    for n in ThesisSwitches.NAMES:
        on[n] = True
        out.append(("+" + n, ThesisSwitches(**on)))
    for n in ThesisSwitches.NAMES:
        out.append((n + " alone", ThesisSwitches(**{n: True})))
    if solar is None:
        solar = lowtran7.available()[0]
    if solar:
        out.append(("+solar_path_radiance", ThesisSwitches(**on, solar_path_radiance=True)))
        out.append(("solar_path_radiance alone", ThesisSwitches(solar_path_radiance=True)))
    return out


def ledger(results: dict) -> list[dict]:
    """Per table: ours/thesis in every mode, the factor of each switch alone, and the check that
    their product accounts for the measured default-to-thesis ratio.

    Parameters
    ----------
    results : dict of str to ModeResult
        Per mode.

    Returns
    -------
    list of dict
        Per table.
    """
    out = []
    for band, det, tau, pixel in TABLES:
        num, th = thesis_table(band, tau, pixel)
        R = {m: table_ratio(res.table(band, tau, pixel), th) for m, res in results.items()}
        row = {"table": num, "band": band, "detector": det, "integration_time_s": tau, "pixel": pixel, "ratio": R}
        if "default" in R and "+table_cutoffs" in R:
            f = {n: R[n + " alone"] / R["default"] for n in ThesisSwitches.NAMES if n + " alone" in R}
            row["factor_alone"] = f
            row["product_of_factors"] = float(np.prod(list(f.values())))
            row["measured_factor"] = R["+table_cutoffs"] / R["default"]
            row["closure"] = row["product_of_factors"] / row["measured_factor"] - 1
        if "+solar_path_radiance" in R:  # not a --thesis switch: its factors apart, outside the closure
            row["solar_factor_alone"] = R["solar_path_radiance alone"] / R["default"]
            row["solar_factor_on_thesis"] = R["+solar_path_radiance"] / R["+table_cutoffs"]
        out.append(row)
    return out


def path_radiance_diagnostic(st: Study) -> dict:
    """Attribution, not a switch: the path-radiance scale s per band that makes the ``--thesis``
    background SNR at (0, 0), 1 ms equal the thesis' (Tables 4.11 / 4.13), and the hot-spot tables'
    ours/thesis ranges with it (cells with eps > 0 and eps = 0).  Our LOWTRAN7 path radiances are an
    input the thesis does not print; this measures how much of the remaining difference they carry.
    Nothing else in the study uses s.

    Parameters
    ----------
    st : Study
        The study.

    Returns
    -------
    dict
        Per band the scales [1] and ratio ranges [1].
    """
    sw = ThesisSwitches.all()
    out = {}
    for band, det in STUDY_BANDS:
        target = thesis_table(band, 1e-3, "background")[1][0, 0]

        def snr_bg(s):
            r = st.evaluate(sw, configs=[(0.0, 0.0)], taus=(1e-3,), bands=((band, det),), maps_at=None,
                            path_scale={band: s})
            return next(x["snr"] for x in r.rows if x["pixel"] == "background") - target

        scale = float(brentq(snr_bg, 0.2, 5.0, xtol=1e-6))
        # the mirror cell (rho_s = 1): the target neither emits nor reflects diffusely, so the only target light
        # in the background pixel is the specular sky's wings; the scale fitted there is the path radiance's
        mirror_target = thesis_table(band, 1e-3, "background")[1][0, -1]

        def snr_mirror(s):
            r = st.evaluate(sw, configs=[(1.0, 0.0)], taus=(1e-3,), bands=((band, det),), maps_at=None,
                            path_scale={band: s})
            return next(x["snr"] for x in r.rows if x["pixel"] == "background") - mirror_target

        scale_mirror = float(brentq(snr_mirror, 0.2, 5.0, xtol=1e-6))
        solar = None
        try:
            f = st.solar_factors(band)
            solar = {"path_factor_band": float(f["path_band"]), "path_factor_bins": [float(x) for x in f["path"]],
                     "sky_diffuse_factor_band": float(np.mean(f["diffuse"]))}
        except Lowtran7Error as exc:  # LOWTRAN7 not built: the diagnostic says so
            solar = {"unavailable": str(exc)}
        res = st.evaluate(sw, bands=((band, det),), maps_at=None, path_scale={band: scale})
        eps = 1 - np.add.outer(RHO_STEPS, RHO_STEPS)
        cells = {}
        for tau in (1e-3, 0.125e-3):
            num, th = thesis_table(band, tau, "hot spot")
            rat = res.table(band, tau, "hot spot") / th
            ok = np.isfinite(rat)
            cells[num] = {"eps_pos": [float(rat[ok & (eps > 1e-9)].min()), float(rat[ok & (eps > 1e-9)].max())],
                          "eps_0": [float(rat[ok & (eps <= 1e-9)].min()), float(rat[ok & (eps <= 1e-9)].max())]}
        out[band] = {"path_scale": scale, "path_scale_mirror_cell": scale_mirror, "solar_noon": solar,
                     "hot_spot_ratio_ranges": cells}
    return out


# --------------------------------------------------------------------------- the tables' numbers
def table_rows(res: ModeResult) -> list[dict]:
    """The cells of Tables 4.3-4.14 in one mode beside the thesis' values.

    Parameters
    ----------
    res : ModeResult
        One ledger mode's evaluation (:meth:`Study.evaluate`).

    Returns
    -------
    list of dict
        One row per cell the thesis prints: ``table``, ``band``, ``detector``, ``integration_time_s`` [s], ``pixel``,
        ``rho_spec``, ``rho_diff`` [1], ``snr_ours``, ``snr_thesis``, ``ratio`` [1].
    """
    rows = []
    for band, det, tau, pixel in TABLES:
        num, th = thesis_table(band, tau, pixel)
        ours = res.table(band, tau, pixel)
        for i in range(11):
            for j in range(11):
                if np.isfinite(th[i, j]):
                    rows.append({"table": num, "band": band, "detector": det, "integration_time_s": tau, "pixel": pixel,
                                 "rho_spec": RHO_STEPS[j], "rho_diff": RHO_STEPS[i], "snr_ours": float(ours[i, j]),
                                 "snr_thesis": float(th[i, j]), "ratio": float(ours[i, j] / th[i, j])})
    return rows


def table_415(res: ModeResult) -> list[dict]:
    """Table 4.15 (noise terms at the hot spot, rho_s = 0.2, rho_d = 0.3): ours and the thesis'.

    Parameters
    ----------
    res : ModeResult
        One ledger mode's evaluation.

    Returns
    -------
    list of dict
        One row per (column, term): ``column`` (detector and integration time), ``term`` (a noise term or
        ``total``), ``ours_e`` and ``thesis_e`` [e- rms], ``ratio`` [1].
    """
    th = thesis_data()["tables"]["4.15"]["noise_e"]
    rows = []
    for band, det in STUDY_BANDS:
        for tau in (0.125e-3, 1e-3):
            r = next(x for x in res.rows if x["band"] == band and x["pixel"] == "hot spot" and
                     abs(x["integration_time_s"] - tau) < 1e-12 and abs(x["rho_spec"] - 0.2) < 1e-9 and
                     abs(x["rho_diff"] - 0.3) < 1e-9)
            key = f"{det}_{tau * 1e3:g}ms"
            for k in list(NOISE_NAMES) + ["total"]:
                ours = r["noise_e"] if k == "total" else r[f"{k}_e"]
                rows.append({"column": key, "term": k, "ours_e": ours, "thesis_e": th[key][k],
                             "ratio": ours / th[key][k]})
    return rows


#: samples per pixel per pass of the study's renders: the single render's accuracy-matched default (9 spp with the
#: closed-form diffuse and specular layers, docs/benchmarks.md); 64 (every pass rendered) before
STUDY_SPP = 9
#: how the study renders (and its full simulations in :func:`verify`): the closed-form layers where they hold
STUDY_RENDER = {"closed_form_diffuse": True, "closed_form_specular": True}


@dataclass
class StudyResult:
    """The study's typed result (:func:`run_study`), written by :func:`mitsuba_ir.report.study.write_study`.

    Attributes
    ----------
    study : Study
        The evaluator (its renders, optics and blurs, reused by the report's figures).
    results : dict of str to ModeResult
        Every ledger mode's evaluation (:func:`ledger_modes`).
    main : str
        The mode whose SNRs are the study's tables: ``+table_cutoffs`` (``thesis``) or ``default``.
    mode : str
        ``thesis`` or ``default``.
    ledger : list of dict
        Per table, ours/thesis in every mode and the switches' factors (:func:`ledger`).
    diagnostic : dict
        The path-radiance attribution (:func:`path_radiance_diagnostic`).
    seconds : dict
        ``evaluate`` [s] (every mode) and ``renders`` [s] per (band, geometry).
    started : float
        ``time.perf_counter()`` at the start, so that a writer can state the whole run's time [s].
    """

    study: Study
    results: dict
    main: str
    mode: str
    ledger: list
    diagnostic: dict
    seconds: dict
    started: float

    @property
    def main_result(self) -> ModeResult:
        """The main mode's evaluation."""
        return self.results[self.main]


def run_study(cache_dir, thesis: bool = False, sc: Scenario = DEFAULT, spp=None, bins: int = 16, film_size=None,
              progress=None) -> StudyResult:
    # size: the study's options, passed through from the command line
    """Evaluate the study in every ledger mode (they share the renders and blurs); nothing written but the renders'
    cache.

    Parameters
    ----------
    cache_dir : path-like
        Where the study's renders are cached (created).
    thesis : bool
        The main mode: all of the thesis' switches on (``+table_cutoffs``) rather than none (``default``).
    sc : Scenario
        The scenario (Table 4.1 by default).
    spp : int, optional
        Samples per pixel per pass [1] (default :data:`STUDY_SPP`).
    bins : int
        Wavelength bins per band [1].
    film_size : int, optional
        The renders' film side [px] (default: the scenes', 4 x the FPA).
    progress : callable, optional
        ``progress(advance, description)``; :func:`n_steps` steps in all.

    Returns
    -------
    StudyResult
    """
    t0 = time.perf_counter()
    st = Study(Path(cache_dir), sc, spp, bins, film_size, progress=progress)
    with reuse_traces():  # the two bands' cylinders: one geometry, traced once
        for geometry in ("cylinder", "flat"):
            for band, _ in STUDY_BANDS:
                st.render(band, geometry)
    results = {name: st.evaluate(sw) for name, sw in ledger_modes()}
    t_eval = time.perf_counter() - t0
    led = ledger(results)
    diag = path_radiance_diagnostic(st)
    seconds = {"evaluate": t_eval, "renders": {f"{b}_{g}": r.seconds for (b, g), r in st._renders.items()}}
    return StudyResult(st, results, "+table_cutoffs" if thesis else "default", "thesis" if thesis else "default",
                       led, diag, seconds, t0)


def n_steps(bins: int) -> int:
    """Progress steps of a full study: 4 renders (2 bands x 2 geometries) + 4 blur sets.

    Parameters
    ----------
    bins : int
        [1].

    Returns
    -------
    int
    """
    return 4 * (1 + 3 * bins) + 4


# --------------------------------------------------------------------------- brute force
def verify(study: Study, configs, bands=STUDY_BANDS, taus=None) -> list[dict]:
    """Independent full simulations (render at the configuration, then ``run_camera``) against the
    study's linear combination, default mode: max relative SNR difference over every FPA pixel.

    Parameters
    ----------
    study : Study
        The study.
    configs : list of tuple
        (rho_spec, rho_diff) [1].
    bands : tuple
        (band, detector) pairs.
    taus : sequence of float, optional
        [s].

    Returns
    -------
    list of dict
        ``max_rel_snr_diff`` [1] per case.
    """
    taus = taus or study.sc.integration_times_s
    out = []
    for band, det in bands:
        for rs, rd in configs:
            ov = {"rho_spec": rs, "rho_diff": rd}
            if study.film_size:
                ov["film_size"] = int(study.film_size)
            img = render_scene(scene_path(f"detec_{band}.xml"), None, ov, spp=study.spp, bins=study.bins,
                               **STUDY_RENDER).image
            res_lin = study.evaluate(ThesisSwitches(), configs=[(rs, rd)], taus=taus, bands=((band, det),),
                                     maps_at=(rs, rd))
            for tau in taus:
                ref = run_camera(img, det, tau, optics=study.optics, alignment=study.alignment, scenario=study.sc)
                lin = res_lin.maps[(band, tau)]
                rel = np.abs(lin / ref.snr - 1)
                out.append({"band": band, "rho_spec": rs, "rho_diff": rd, "integration_time_s": tau,
                            "max_rel_snr_diff": float(np.max(rel)), "pixels": int(rel.size)})
    return out
