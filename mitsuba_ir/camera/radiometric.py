"""A real array's codes back to photo-electrons, with the variance the conversion leaves: the radiometric calibration
that lets the retrievals run on DN frames after the NUC.

The NUC (:mod:`mitsuba_ir.camera.nuc`) maps every pixel onto the array's mean response C(S), S the photo-electrons
of an ideal pixel. The two views' known signals S1, S2 (:func:`~mitsuba_ir.camera.nuc.flat_field_signal_e`) and
mean codes <y1>, <y2> give its chord; a third uniform view (T3, the check view: a blackbody at the middle of the
NUC's two in radiance-signal, averaged like them) gives its curvature, so that the mean response
C(S) = a + b S + c S^2 -- exact for the array's quadratic non-linearity, whose pixel mean is quadratic in S -- is
inverted per code (:meth:`RadiometricCalibration.to_electrons`) without the chord's bias.

What it cannot remove is per pixel, and stated as a variance [e-^2] at each signal
(:meth:`RadiometricCalibration.variance_e2`):

* the residual fixed pattern: the two-point NUC leaves, per pixel, r_ij(S) = k_ij (S - S1)(S - S2) (the
  non-linearity's spread; zero at the calibration points); the check view measures the spread of k, less its noise
  (its own averaged frames' and the NUC lines' at S3): var r(S) = var_ij(C3) x [(S - S1)(S - S2) / ((S3 - S1)(S3 - S2))]^2;
* the calibration's own noise: the NUC's gain and offset come from ``nuc_frames`` averaged noisy frames of each view,
  so each pixel's line carries their error: e1 ((S2 - S)/(S2 - S1))^2 + e2 ((S - S1)/(S2 - S1))^2, e the views'
  per-pixel error variance (:func:`view_error_dn2`: (sigma^2 + 1/12)/n with sigma the frame's noise in codes, where
  sigma >= 1 code; where less, the rounding's bias per pixel, which averaging does not remove, up to 1/12);
* quantisation: the raw code's rounding, 1/12 DN^2.

The conversion takes the raw codes with the NUC applied in floating point, as radiometric software does with a
science camera's raw counts and its calibration tables: the camera's own NUC-corrected output is rounded to integer
codes again, and after the NUC every pixel of a uniform region sits at nearly the same code, so that second rounding
does not average out over the array (a common-mode bias of up to 0.08 DN = 25 e- on the MWIR preset at 0.125 ms,
varying with the signal).

Each is converted to electrons by the response's slope dS/dC. The frame's own temporal noise (shot, dark, read) is
the camera model's, added by the caller as for the ideal array.

Units: electrons [e-], digital numbers [DN], kelvin [K].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mitsuba_ir.camera.nuc import NUC_SEED_OFFSET, NucTable, averaged_frames, flat_field_signal_e, uniform_exposure
from mitsuba_ir.camera.readout import FixedPattern

#: the check view's seed offset from the NUC's (its frames apart from both views')
CHECK_SEED_OFFSET = 1_000_033


@dataclass(frozen=True)
class RadiometricCalibration:
    """The mean response of a NUC-corrected array and what its conversion leaves.

    Attributes
    ----------
    signals_e : tuple of float
        (S1, S2, S3): the ideal pixel's photo-electrons at T1, T2 and the check view [e-].
    levels_dn : tuple of float
        The corrected codes' means over the good pixels at the three views [DN].
    coefficients : tuple of float
        (a, b, c) of C(S) = a + b S + c S^2 [DN, DN/e-, DN/e-^2].
    residual_dn2 : float
        The check view's spread of the corrected codes, less its noise (its own averaged frames' and the NUC lines'
        at S3) [DN^2].
    view_error_dn2 : tuple of float
        Each NUC view's per-pixel error variance (its ``nuc_frames``-frame average about the noise-free code:
        :func:`view_error_dn2`) [DN^2].
    nuc_frames : int
        Frames averaged per view [1].
    good : ndarray of bool
        The pixels the conversion trusts (not bad, not defective).
    check_temperature_k : float
        The check view's blackbody [K].
    level_sigma_dn : tuple of float
        The 1-sigma of the three mean levels (their views' noise averaged over the frames and the good pixels): the
        conversion's common-mode error, the same for every pixel [DN].
    """

    signals_e: tuple
    levels_dn: tuple
    coefficients: tuple
    residual_dn2: float
    view_error_dn2: tuple
    nuc_frames: int
    good: np.ndarray
    check_temperature_k: float
    level_sigma_dn: tuple = (0.0, 0.0, 0.0)

    def to_electrons(self, code_dn) -> np.ndarray:
        """Photo-electrons of an ideal pixel for corrected codes: the root of C(S) = code next to the chord's.

        Parameters
        ----------
        code_dn : ndarray
            Corrected codes: the raw codes with the NUC applied, not rounded [DN].

        Returns
        -------
        ndarray
            [e-].
        """
        a, b, c = self.coefficients
        y = np.asarray(code_dn, np.float64) - a
        if c == 0.0:
            return y / b
        disc = np.maximum(b * b + 4.0 * c * y, 0.0)
        return 2.0 * y / (b + np.sqrt(disc))  # the root continuous with y / b as c -> 0 (no cancellation)

    def slope_e_per_dn(self, signal_e) -> np.ndarray:
        """dS/dC at a signal: 1 / (b + 2 c S).

        Parameters
        ----------
        signal_e : ndarray
            [e-].

        Returns
        -------
        ndarray
            [e- DN-1].
        """
        a, b, c = self.coefficients
        return 1.0 / (b + 2.0 * c * np.asarray(signal_e, np.float64))

    def level_sensitivity(self, signal_e) -> np.ndarray:
        """dS/dL_j at fixed code: how the converted signal moves per unit error of each mean level, -l_j(S) dS/dC
        (l_j the Lagrange basis on S1, S2, S3).

        Parameters
        ----------
        signal_e : ndarray
            [e-].

        Returns
        -------
        ndarray, shape (3, ...)
            [e- DN-1].
        """
        s = np.asarray(signal_e, np.float64)
        nodes = self.signals_e
        basis = []
        for j in range(3):
            others = [nodes[k] for k in range(3) if k != j]
            basis.append((s - others[0]) * (s - others[1]) / ((nodes[j] - others[0]) * (nodes[j] - others[1])))
        return -np.stack(basis) * self.slope_e_per_dn(s)

    def variance_e2(self, signal_e) -> np.ndarray:
        """What the conversion leaves per pixel at a signal (module docstring): the residual fixed pattern, the
        calibration's noise and the quantisation, in electrons squared.

        Parameters
        ----------
        signal_e : ndarray
            Photo-electrons [e-].

        Returns
        -------
        ndarray
            [e-^2].
        """
        s = np.asarray(signal_e, np.float64)
        s1, s2, s3 = self.signals_e
        shape = ((s - s1) * (s - s2) / ((s3 - s1) * (s3 - s2))) ** 2
        w1, w2 = (s2 - s) / (s2 - s1), (s - s1) / (s2 - s1)
        cal = self.view_error_dn2[0] * w1**2 + self.view_error_dn2[1] * w2**2
        dn2 = self.residual_dn2 * shape + cal + 1.0 / 12.0
        return dn2 * self.slope_e_per_dn(s) ** 2


#: points across one code at which :func:`view_error_dn2` averages the rounding's per-pixel bias
CODE_PHASES = 64


def view_error_dn2(camera, signal_e: float, n: int) -> float:
    """The error variance of one pixel's ``n``-frame average of a uniform view about its noise-free code [DN^2]:
    the rounding's bias squared plus the average's variance, both from the code's exact moments
    (:meth:`~mitsuba_ir.camera.readout.Readout.code_moments` of the frame's normal code, sense-node noise x K),
    averaged over where the pixel's mean falls within a code (the fixed pattern spreads the pixels over many
    codes). With a noise of a code or more it is (sigma^2 + 1/12) / n; with less, the rounding no longer averages
    out over the frames: a bias per pixel, fixed for the calibration, tending to 1/12 whatever ``n``.

    Parameters
    ----------
    camera : CameraModel
        The camera (its readout with an ADC).
    signal_e : float
        Mean photo-electrons of an ideal pixel [e-].
    n : int
        Frames averaged [1].

    Returns
    -------
    float
        [DN^2].
    """
    ro = camera.digital
    s, noise, dark = uniform_exposure(camera, signal_e, (1, 1))
    shot = float(s[0, 0]) + dark
    read = float(camera.read_sigma_e({k: v[0:1, 0:1] for k, v in noise.items()})[0, 0]) ** 2
    sigma = np.sqrt(shot + read) * ro.dn_per_e
    mid = np.floor(0.5 * ro.max_dn)  # a code far from the range's ends
    m = mid + (np.arange(CODE_PHASES) + 0.5) / CODE_PHASES
    mean, var = ro.code_moments(m, np.full_like(m, sigma))
    return float(np.mean((mean - m) ** 2) + np.mean(var) / int(n))


def radiometric_calibration(camera, band_m: tuple, table: NucTable, shape: tuple, seed: int = 0,
                            fp: FixedPattern | None = None, check_temperature_k: float | None = None
                            ) -> RadiometricCalibration:
    """The radiometric calibration of a NUC-corrected array from its NUC views and a check view.

    Parameters
    ----------
    camera : CameraModel
        The camera (its readout with an ADC).
    band_m : tuple of float
        The band (lo, hi) [m].
    table : NucTable
        The array's NUC.
    shape : tuple of int
        The FPA's (rows, columns).
    seed : int
        The calibration's seed (as the NUC's).
    fp : FixedPattern, optional
        The fixed pattern (default: the camera's).
    check_temperature_k : float, optional
        The check view's blackbody [K] (default: where the ideal pixel's signal is midway between the NUC views').

    Returns
    -------
    RadiometricCalibration
    """
    fp = fp if fp is not None else camera.fixed_pattern(shape)
    s1, s2 = (flat_field_signal_e(camera, band_m, t) for t in (table.t1_k, table.t2_k))
    t3 = check_temperature_k if check_temperature_k is not None else _midway_temperature(camera, band_m, table, s1, s2)
    s3 = flat_field_signal_e(camera, band_m, t3)
    n = int(camera.readout.nuc_frames)
    y3 = averaged_frames(camera, s3, shape, n, int(seed) + NUC_SEED_OFFSET + CHECK_SEED_OFFSET, fp)
    c3 = table.gain * y3 + table.offset_dn
    good = ~(table.bad | fp.defective)
    levels = (float(np.mean(table.level1_dn[good])), float(np.mean(table.level2_dn[good])), float(np.mean(c3[good])))
    c, b, a = np.polyfit([s1, s2, s3], levels, 2)
    views = (view_error_dn2(camera, s1, n), view_error_dn2(camera, s2, n))
    # the check view's spread less what is noise in it: its own averaged frames' error and the NUC lines' at S3
    w1, w2 = (s2 - s3) / (s2 - s1), (s3 - s1) / (s2 - s1)
    noise3 = view_error_dn2(camera, s3, n) + views[0] * w1**2 + views[1] * w2**2
    residual = max(float(np.var(c3[good])) - noise3, 0.0)
    n_good = max(int(np.count_nonzero(good)), 1)
    level_sigma = (float(np.sqrt(views[0] / n_good)), float(np.sqrt(views[1] / n_good)),
                   float(np.sqrt(noise3 / n_good)))
    return RadiometricCalibration((s1, s2, s3), levels, (float(a), float(b), float(c)), residual, views, n, good,
                                  float(t3), level_sigma)


def _midway_temperature(camera, band_m, table: NucTable, s1: float, s2: float) -> float:
    """The blackbody temperature whose ideal signal is (S1 + S2) / 2 (bisection on the monotonic S(T))."""
    lo, hi = sorted((table.t1_k, table.t2_k))
    target = 0.5 * (s1 + s2)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if flat_field_signal_e(camera, band_m, mid) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class ConvertedFrame:
    """A real array's frame in photo-electrons on the whole FPA, and what the conversion knows about it.

    Attributes
    ----------
    electrons : ndarray
        The raw codes with the NUC applied in floating point, converted to photo-electrons of an ideal pixel (no dark
        charge) [e-].
    usable : ndarray of bool
        Pixels to trust: good in the calibration (not bad, not defective), not saturated (full well or the top raw
        code), finite.
    radiometric : RadiometricCalibration
        The conversion (its :meth:`~RadiometricCalibration.variance_e2` the variance it leaves).
    """

    electrons: np.ndarray
    usable: np.ndarray
    radiometric: RadiometricCalibration


def converted_frame(result, camera, band_m: tuple, seed: int) -> ConvertedFrame:
    """A real camera's output (:func:`~mitsuba_ir.camera.pipeline.run_camera` with a readout that has a NUC) back to
    photo-electrons: its raw codes through the NUC in floating point (the module's note on why not its rounded
    output), then :meth:`RadiometricCalibration.to_electrons` of the array's calibration (the NUC's views and a check
    view, the same seed).

    Parameters
    ----------
    result : CameraResult
        The camera's output (its ``dn_raw``, ``nuc``, ``fixed_pattern``, ``saturated``).
    camera : CameraModel
        The same camera (its readout).
    band_m : tuple of float
        The band (lo, hi) [m].
    seed : int
        The frame's seed (the calibration's).

    Returns
    -------
    ConvertedFrame
    """
    if result.nuc is None:
        raise ValueError("a real array's codes back to electrons need its NUC (nuc_temperatures_k)")
    rc = radiometric_calibration(camera, band_m, result.nuc, result.dn_raw.shape, seed, result.fixed_pattern)
    e = rc.to_electrons(result.nuc.apply(result.dn_raw))
    usable = np.isfinite(e) & ~np.asarray(result.saturated, bool) & rc.good & (result.dn_raw < camera.digital.max_dn)
    return ConvertedFrame(e, usable, rc)
