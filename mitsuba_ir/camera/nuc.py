"""Calibration of a real array: a two-point non-uniformity correction (NUC) from two uniform blackbody views, and
bad-pixel replacement.

The camera looks at a uniform blackbody filling its field at T1 and at T2 (a lab source or the camera's shutter:
no atmosphere), :data:`~mitsuba_ir.config.readout.ReadoutSpec.nuc_frames` frames each through the same optics,
array and readout (:func:`flat_field_signal_e`). Per pixel, the mean codes y1, y2 of the two views give a gain and an
offset that map the pixel onto the array's mean response::

    C_ij = <y1> + (y_ij - y1_ij) (<y2> - <y1>) / (y2_ij - y1_ij)

Pixels that barely respond (responsivity below half the median), sit at the top code or stand out of the
responsivity's distribution by more than :data:`BAD_PIXEL_SIGMA` robust sigmas are bad: replaced by the median of
their good 3 x 3 neighbours. A linear array with PRNU and offsets is corrected exactly at every scene temperature
(the calibration frames' noise aside); a pixel-to-pixel spread of the non-linearity leaves a residual that is zero at
T1 and T2 and grows away from them (:func:`residual_nonuniformity`; to first order in beta,
C_ij - <C> = (<y2> - <y1>) (S - S1)(S - S2) / ((S2 - S1) FW) (beta_ij - <beta>)).

Units: kelvin [K], electrons [e-], digital numbers [DN].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mitsuba_ir.camera.readout import FixedPattern
from mitsuba_ir.camera.signal import image_gain, signal_weight
from mitsuba_ir.io import nuc_cache
from mitsuba_ir.physics.radiometry import planck

#: a pixel whose responsivity lies this many robust sigmas (1.4826 x the median absolute deviation) from the median
#: is bad (PRNU of a few per cent stays far inside)
BAD_PIXEL_SIGMA = 8.0

#: the seed offset of the calibration views' frames (apart from the scene's frame seeds)
NUC_SEED_OFFSET = 7_000_003


def flat_field_signal_e(camera, band_m: tuple, temperature_k: float, n_nodes: int = 256) -> float:
    """Mean photo-electrons of an ideal pixel viewing a uniform blackbody that fills the aperture.

    S = tau_int sum_i eta(lambda_i) lambda_i / (h c) p^2 dlambda G(lambda_i) B(lambda_i, T) over the band (midpoint
    rule, ``n_nodes`` nodes), with p the pixel pitch and G the optics' image gain (:mod:`mitsuba_ir.camera.signal`):
    a uniform field is unchanged by the blur.

    Parameters
    ----------
    camera : CameraModel
        The camera (optics, detector, integration time, pitch).
    band_m : tuple of float
        The band (lo, hi) [m].
    temperature_k : float
        The blackbody's temperature [K].
    n_nodes : int
        Quadrature nodes [1].

    Returns
    -------
    float
        [e-].
    """
    lo, hi = (float(x) for x in band_m)
    edges = np.linspace(lo, hi, int(n_nodes) + 1)
    lam = 0.5 * (edges[1:] + edges[:-1])
    dlam_nm = (hi - lo) / int(n_nodes) * 1e9
    pitch = float(camera.scenario.pixel_pitch_m)
    rate = signal_weight(lam, dlam_nm, pitch, camera.detector.quantum_efficiency(lam))
    radiance_nm = planck(lam, float(temperature_k)) * 1e-9  # W m-2 sr-1 nm-1
    return float(camera.integration_time_s * np.sum(rate * image_gain(camera.optics, lam, camera.image_distance_m)
                                                    * radiance_nm))


def uniform_exposure(camera, signal_e: float, shape: tuple) -> tuple:
    """A uniform exposure's inputs to :meth:`CameraModel.digital_frame`: the signal, its noise terms and the dark
    charge.

    Parameters
    ----------
    camera : CameraModel
        The camera.
    signal_e : float
        Mean photo-electrons of an ideal pixel [e-].
    shape : tuple of int
        The FPA's (rows, columns).

    Returns
    -------
    signal : ndarray
        [e-].
    noise : dict of str to ndarray
        The noise terms [e- rms].
    dark_e : float
        Mean dark charge [e-].
    """
    s = np.full(shape, float(signal_e))
    nz = camera.noise(s)
    noise = {k: np.broadcast_to(np.asarray(v, float), shape) for k, v in nz.items() if k != "dark_current_e_s"}
    return s, noise, float(nz["dark_current_e_s"]) * camera.integration_time_s


def uniform_frames(camera, signal_e: float, shape: tuple, n: int, seed: int, fp: FixedPattern | None = None):
    """``n`` raw digital frames of a uniform exposure (seeds ``seed``, ``seed + 1``, ...).

    Parameters
    ----------
    camera : CameraModel
        The camera (its readout with an ADC).
    signal_e : float
        Mean photo-electrons of an ideal pixel [e-].
    shape : tuple of int
        The FPA's (rows, columns).
    n : int
        Frames [1].
    seed : int
        The first frame's seed.
    fp : FixedPattern, optional
        The fixed pattern (default: the camera's).

    Returns
    -------
    ndarray, shape (n, rows, columns)
        [DN].
    """
    fp = fp if fp is not None else camera.fixed_pattern(shape)
    s, noise, dark = uniform_exposure(camera, signal_e, shape)
    return np.stack([camera.digital_frame(s, noise, dark, seed + i, fp)[0] for i in range(int(n))])


def averaged_frames(camera, signal_e: float, shape: tuple, n: int, seed: int, fp: FixedPattern | None = None,
                    exact: bool = False) -> np.ndarray:
    """The mean of ``n`` raw digital frames of a uniform exposure, as a calibration averages them.

    Drawn from its moments: each frame's code is a rounded, clipped normal
    (:meth:`~mitsuba_ir.camera.readout.Readout.frame_moments_dn`, exact Poisson moments through the non-linearity),
    whose mean and variance :meth:`~mitsuba_ir.camera.readout.Readout.code_moments` gives; the average of ``n`` is
    one normal draw per pixel with those moments (seed ``seed``). Dead, hot and stuck pixels read their constant codes;
    a pixel whose charge reaches the full well has its ``n`` frames drawn one by one as the camera draws a frame
    (seeds ``seed + 1`` ... ``seed + n``). So a view costs one draw per pixel instead of ``n`` Poisson and normal
    draws, with the mean and variance of the frames' average per pixel (tested against ``exact=True``).

    Parameters
    ----------
    camera : CameraModel
        The camera (its readout with an ADC).
    signal_e : float
        Mean photo-electrons of an ideal pixel [e-].
    shape : tuple of int
        The FPA's (rows, columns).
    n : int
        Frames averaged [1].
    seed : int
        The view's seed (it uses ``seed`` ... ``seed + n``).
    fp : FixedPattern, optional
        The fixed pattern (default: the camera's).
    exact : bool
        Draw every pixel's ``n`` frames (:func:`uniform_frames`, seeds ``seed + 1`` ...).

    Returns
    -------
    ndarray, shape (rows, columns)
        [DN].
    """
    fp = fp if fp is not None else camera.fixed_pattern(shape)
    if exact:
        return uniform_frames(camera, signal_e, shape, n, seed + 1, fp).mean(axis=0)
    s, noise, dark = uniform_exposure(camera, signal_e, shape)
    ro = camera.digital
    mean, sigma, normal = ro.frame_moments_dn(s, dark, camera.read_sigma_e(noise), fp)
    out = np.empty(shape)
    out[normal] = ro.averaged_dn(*ro.code_moments(mean[normal], sigma[normal]), n, np.random.default_rng(seed))
    out[fp.dead] = np.clip(np.rint(ro.spec.adc_offset_dn), 0, ro.max_dn)
    out[fp.hot] = ro.max_dn
    out[fp.stuck] = fp.stuck_dn[fp.stuck]
    full = ~normal & ~fp.defective
    if full.any():
        sub = fp.window(full)
        nz = {k: v[full] for k, v in noise.items()}
        out[full] = np.mean([camera.digital_frame(s[full], nz, dark, seed + 1 + i, sub)[0] for i in range(int(n))],
                            axis=0)
    return out


def flat_frames(camera, band_m: tuple, temperature_k: float, shape: tuple, n: int, seed: int,
                fp: FixedPattern | None = None):
    """``n`` raw digital frames of a uniform blackbody view.

    Parameters
    ----------
    camera : CameraModel
        The camera (its readout with an ADC).
    band_m : tuple of float
        The band (lo, hi) [m].
    temperature_k : float
        The blackbody's temperature [K].
    shape : tuple of int
        The FPA's (rows, columns).
    n : int
        Frames [1].
    seed : int
        The first frame's seed (then seed + 1, ...).
    fp : FixedPattern, optional
        The fixed pattern (default: the camera's).

    Returns
    -------
    ndarray, shape (n, rows, columns)
        [DN].
    """
    return uniform_frames(camera, flat_field_signal_e(camera, band_m, temperature_k), shape, n, seed, fp)


def replace_bad_pixels(image, bad) -> np.ndarray:
    """Each bad pixel replaced by the median of its good 3 x 3 neighbours (growing the window where none is good).

    Parameters
    ----------
    image : ndarray
        The frame [any unit].
    bad : ndarray of bool
        The bad pixels.

    Returns
    -------
    ndarray
        The frame with its bad pixels replaced [unit of image].
    """
    out = np.array(image, np.float64, copy=True)
    good = ~np.asarray(bad, bool)
    h, w = out.shape
    for r, c in zip(*np.nonzero(~good)):
        for half in (1, 2, 3, 5, 8):
            r0, r1, c0, c1 = max(r - half, 0), min(r + half + 1, h), max(c - half, 0), min(c + half + 1, w)
            vals = np.asarray(image, np.float64)[r0:r1, c0:c1][good[r0:r1, c0:c1]]
            if vals.size:
                out[r, c] = np.median(vals)
                break
    return out


@dataclass(frozen=True)
class NucTable:
    """A two-point NUC.

    Attributes
    ----------
    t1_k, t2_k : float
        The calibration temperatures [K].
    level1_dn, level2_dn : ndarray
        Each pixel's mean code at T1 and T2 [DN].
    bad : ndarray of bool
        The bad pixels (replaced after the correction).
    """

    t1_k: float
    t2_k: float
    level1_dn: np.ndarray
    level2_dn: np.ndarray
    bad: np.ndarray

    @property
    def gain(self) -> np.ndarray:
        """Per-pixel gain onto the array's mean response [1] (1 at bad pixels)."""
        good = ~self.bad
        d = self.level2_dn - self.level1_dn
        mean = float(np.mean(d[good]))
        return np.where(good & (d != 0), mean / np.where(d != 0, d, 1.0), 1.0)

    @property
    def offset_dn(self) -> np.ndarray:
        """Per-pixel offset [DN]: C = gain x y + offset."""
        good = ~self.bad
        return float(np.mean(self.level1_dn[good])) - self.gain * self.level1_dn

    def apply(self, dn) -> np.ndarray:
        """Correct a frame (or a stack of frames) and replace its bad pixels.

        Parameters
        ----------
        dn : ndarray, shape (rows, columns) or (n, rows, columns)
            Raw codes [DN].

        Returns
        -------
        ndarray
            Corrected codes (not rounded) [DN].
        """
        c = self.gain * np.asarray(dn, np.float64) + self.offset_dn
        if c.ndim == 2:
            return replace_bad_pixels(c, self.bad)
        return np.stack([replace_bad_pixels(f, self.bad) for f in c])


def bad_pixels(level1_dn, level2_dn, max_dn: int) -> np.ndarray:
    """The pixels a NUC cannot trust, from the two calibration views' mean codes.

    Parameters
    ----------
    level1_dn, level2_dn : ndarray
        Mean codes at T1 < T2 (or T1 > T2) [DN].
    max_dn : int
        The ADC's top code.

    Returns
    -------
    ndarray of bool
    """
    d = np.abs(np.asarray(level2_dn, float) - np.asarray(level1_dn, float))
    med = float(np.median(d))
    mad = 1.4826 * float(np.median(np.abs(d - med)))
    out = (d < 0.5 * med) | (np.maximum(level1_dn, level2_dn) >= max_dn - 0.5)
    if mad > 0:
        out |= np.abs(d - med) > BAD_PIXEL_SIGMA * mad
    return out


def flat_level_dn(camera, band_m: tuple, temperature_k: float, shape: tuple, fp: FixedPattern | None = None):
    """The noise-free mean code of each pixel viewing a uniform blackbody (:meth:`Readout.expected_dn`).

    Parameters
    ----------
    camera : CameraModel
        The camera (its readout with an ADC).
    band_m : tuple of float
        The band (lo, hi) [m].
    temperature_k : float
        The blackbody's temperature [K].
    shape : tuple of int
        The FPA's (rows, columns).
    fp : FixedPattern, optional
        The fixed pattern (default: the camera's).

    Returns
    -------
    ndarray
        [DN].
    """
    fp = fp if fp is not None else camera.fixed_pattern(shape)
    s = np.full(shape, flat_field_signal_e(camera, band_m, temperature_k))
    dark = float(camera.noise(s[:1, :1])["dark_current_e_s"]) * camera.integration_time_s
    return camera.digital.expected_dn(s, dark, fp)


def two_point_nuc(camera, band_m: tuple, shape: tuple, seed: int = 0, fp: FixedPattern | None = None,
                  temperatures_k: tuple | None = None, n_frames: int | None = None,
                  noise_free: bool = False) -> NucTable:
    """Calibrate the camera's array by two uniform blackbody views.

    Parameters
    ----------
    camera : CameraModel
        The camera (its readout with an ADC).
    band_m : tuple of float
        The band (lo, hi) [m].
    shape : tuple of int
        The FPA's (rows, columns).
    seed : int
        The calibration frames' seed (offset by :data:`NUC_SEED_OFFSET`).
    fp : FixedPattern, optional
        The fixed pattern (default: the camera's).
    temperatures_k : tuple of float, optional
        (T1, T2) [K] (default: the readout's ``nuc_temperatures_k``).
    n_frames : int, optional
        Frames averaged per view (default: the readout's ``nuc_frames``).
    noise_free : bool
        Calibrate on the views' noise-free means (:func:`flat_level_dn`) instead of averaged noisy frames.

    Returns
    -------
    NucTable
    """
    spec = camera.readout
    t = temperatures_k if temperatures_k is not None else (spec.nuc_temperatures_k if spec else None)
    if t is None:
        raise ValueError("a NUC needs two temperatures: give nuc_temperatures_k (--nuc T1,T2)")
    n = int(n_frames if n_frames is not None else spec.nuc_frames)
    fp = fp if fp is not None else camera.fixed_pattern(shape)
    if noise_free:
        y1, y2 = (flat_level_dn(camera, band_m, tt, shape, fp) for tt in t)
    else:
        s0 = int(seed) + NUC_SEED_OFFSET
        y1, y2 = (averaged_frames(camera, flat_field_signal_e(camera, band_m, tt), shape, n, s0 + i * (n + 1), fp)
                  for i, tt in enumerate(t))
    bad = bad_pixels(y1, y2, camera.digital.max_dn)
    if bad.mean() > 0.5:
        top = camera.digital.max_dn
        raise ValueError(f"NUC at {t[0]:g} K and {t[1]:g} K: {100 * bad.mean():.0f} % of the pixels are bad (the views' "
                         f"median codes {np.median(y1):.0f} and {np.median(y2):.0f} of {top}): the views saturate the "
                         "ADC or do not respond; choose NUC temperatures (or an ADC range and black level) that fit")
    return NucTable(float(t[0]), float(t[1]), y1, y2, bad)


_CALIBRATED: dict = {}


def calibrated(camera, band_m: tuple, shape: tuple, seed: int = 0, fp: FixedPattern | None = None) -> NucTable:
    """:func:`two_point_nuc` of the camera, computed once and kept as a camera keeps its calibration: in this
    process and on disk (:mod:`mitsuba_ir.io.nuc_cache`), keyed by everything it depends on (the camera model with
    its readout, the band, the FPA, the seed).

    Parameters
    ----------
    camera : CameraModel
        The camera (its readout with an ADC and NUC temperatures).
    band_m : tuple of float
        The band (lo, hi) [m].
    shape : tuple of int
        The FPA's (rows, columns).
    seed : int
        The calibration frames' seed.
    fp : FixedPattern, optional
        The fixed pattern (default: the camera's; it follows from the readout, so it is not part of the key).

    Returns
    -------
    NucTable
    """
    key = nuc_cache.nuc_key(camera, tuple(float(b) for b in band_m), tuple(int(n) for n in shape), int(seed))
    if key not in _CALIBRATED:
        got = nuc_cache.load(key)
        if got is None:
            t = two_point_nuc(camera, band_m, shape, seed, fp)
            nuc_cache.store(key, {"t1_k": t.t1_k, "t2_k": t.t2_k, "level1_dn": t.level1_dn,
                                  "level2_dn": t.level2_dn, "bad": t.bad})
        else:
            t = NucTable(float(got["t1_k"]), float(got["t2_k"]), got["level1_dn"], got["level2_dn"],
                         got["bad"].astype(bool))
        _CALIBRATED[key] = t
    return _CALIBRATED[key]


def residual_nonuniformity(camera, band_m: tuple, table: NucTable, temperatures_k, shape: tuple,
                           fp: FixedPattern | None = None) -> dict:
    """The fixed pattern left after the NUC against the scene temperature: the spatial spread of the corrected
    noise-free frame of a uniform blackbody at each temperature, over the good pixels.

    Parameters
    ----------
    camera : CameraModel
        The camera (its readout with an ADC).
    band_m : tuple of float
        The band (lo, hi) [m].
    table : NucTable
        The NUC.
    temperatures_k : sequence of float
        Scene temperatures [K].
    shape : tuple of int
        The FPA's (rows, columns).
    fp : FixedPattern, optional
        The fixed pattern (default: the camera's).

    Returns
    -------
    dict
        ``temperature_k`` [K]; ``residual_dn`` [DN], ``residual_percent`` (of the mean signal above the black level)
        [%], ``residual_k`` (the spread over the mean response's slope: a temperature) [K]; ``raw_dn`` [DN], the
        spread before the correction; ``saturated_k``: the temperatures left out, where a good pixel reaches the ADC's
        top code [K].
    """
    fp = fp if fp is not None else camera.fixed_pattern(shape)
    ro, good = camera.digital, ~(table.bad | fp.defective)
    out = {k: [] for k in ("temperature_k", "residual_dn", "residual_percent", "residual_k", "raw_dn", "saturated_k")}
    for T in np.asarray(temperatures_k, float):
        y = [flat_level_dn(camera, band_m, tt, shape, fp) for tt in (T, T + 0.5)]
        if np.max(y[1][good]) >= ro.max_dn - 0.5:
            out["saturated_k"].append(float(T))
            continue
        c = table.gain * y[0] + table.offset_dn
        c_hi = table.gain * y[1] + table.offset_dn
        dy = float(np.mean(c_hi[good]) - np.mean(c[good])) / 0.5
        r = float(np.std(c[good]))
        out["temperature_k"].append(float(T))
        out["residual_dn"].append(r)
        out["residual_percent"].append(100.0 * r / max(float(np.mean(c[good])) - ro.spec.adc_offset_dn, 1e-300))
        out["residual_k"].append(r / dy)
        out["raw_dn"].append(float(np.std(y[0][good])))
    return out
