"""The readout of a real focal-plane array: its fixed pattern and its ADC, on the camera model's electrons.

A frame of a real array (:meth:`Readout.expose`, then :meth:`Readout.digitize`)::

    charge   = min(Poisson(g_ij S_ij) + Poisson(D), full well)       photo-electrons (PRNU: g_ij) and dark charge
    e_ij     = charge (1 + beta_ij charge / full well) + o_ij + n     non-linearity, offsets (DSNU, column, row), read
    DN_ij    = clip(rint(offset_DN + K e_ij), 0, 2^bits - 1)         the ADC; K = conversion gain / LSB [DN/e-]

with dead pixels reading the black level, hot pixels full scale and stuck pixels each its own code whatever the scene.
``g``, ``beta``, ``o`` and the defect maps are the
camera's fixed pattern (:func:`fixed_pattern`): seeded by the spec's ``fpn_seed``, the same in every frame and
run, drawn in a fixed order so that changing one spread leaves the other maps as they were. With every flaw off the
charge is drawn exactly as :meth:`mitsuba_ir.camera.model.CameraModel.frame` draws it (the same seed, the same
numbers).

Units: electrons [e-], digital numbers [DN].
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from scipy.special import ndtr

from mitsuba_ir.config.readout import ReadoutSpec


@dataclass(frozen=True)
class FixedPattern:
    """A camera's per-pixel flaws.

    Attributes
    ----------
    gain : ndarray
        Photo-response gain per pixel, 1 + PRNU [1].
    offset_e : ndarray
        Electronic offset per pixel (DSNU + column + row) [e-].
    beta : ndarray
        Quadratic non-linearity at the full well per pixel [1].
    dead, hot, stuck : ndarray of bool
        Defective pixels: no response (the black level), full scale, one code whatever the scene.
    stuck_dn : ndarray
        A stuck pixel's code (0 elsewhere) [DN].
    """

    gain: np.ndarray
    offset_e: np.ndarray
    beta: np.ndarray
    dead: np.ndarray
    hot: np.ndarray
    stuck: np.ndarray
    stuck_dn: np.ndarray

    @property
    def defective(self) -> np.ndarray:
        """Dead, hot or stuck."""
        return self.dead | self.hot | self.stuck

    def window(self, where) -> FixedPattern:
        """The pattern of a window or a subset of the pixels (every map indexed alike).

        Parameters
        ----------
        where : tuple of slice or ndarray of bool
            The index.

        Returns
        -------
        FixedPattern
        """
        return FixedPattern(*(getattr(self, f.name)[where] for f in fields(self)))


def fixed_pattern(spec: ReadoutSpec, shape: tuple) -> FixedPattern:
    """The seeded fixed pattern of ``spec`` on an FPA of ``shape``.

    Parameters
    ----------
    spec : ReadoutSpec
        The readout.
    shape : tuple of int
        (rows, columns) of the FPA.

    Returns
    -------
    FixedPattern
    """
    h, w = (int(n) for n in shape)
    rng = np.random.default_rng(spec.fpn_seed)
    # every map drawn, in this order, whatever the spreads (one spread changed leaves the others' maps)
    n_gain, n_off = rng.standard_normal((h, w)), rng.standard_normal((h, w))
    n_col, n_row = rng.standard_normal(w), rng.standard_normal(h)
    n_beta, u = rng.standard_normal((h, w)), rng.random((h, w))
    u_code = rng.random((h, w))  # drawn after the others: the stuck pixels' codes leave the earlier maps as they were
    gain = np.maximum(1.0 + spec.prnu_percent / 100.0 * n_gain, 0.0)
    offset = spec.dsnu_e * n_off + spec.column_offset_e * n_col[None, :] + spec.row_offset_e * n_row[:, None]
    beta = (spec.nonlinearity_percent + spec.nonlinearity_spread_percent * n_beta) / 100.0
    d, hh = spec.dead_pixel_rate, spec.dead_pixel_rate + spec.hot_pixel_rate
    dead, hot, stuck = u < d, (u >= d) & (u < hh), (u >= hh) & (u < hh + spec.stuck_pixel_rate)
    for r, c, kind in spec.defects:  # a measured defect map, on top of the rates
        if not (r < h and c < w):
            raise ValueError(f"readout defects: pixel ({r}, {c}) lies outside the {h} x {w} FPA")
        dead[r, c], hot[r, c], stuck[r, c] = kind == "dead", kind == "hot", kind == "stuck"
    levels = 2 ** spec.adc_bits if spec.adc_bits is not None else 1
    stuck_dn = np.where(stuck, np.minimum(np.floor(u_code * levels), levels - 1), 0.0)
    return FixedPattern(gain, offset, beta, dead, hot, stuck, stuck_dn)


#: the most (pixels x codes) :func:`clipped_code_moments` sums at once (its memory: a few arrays of this many floats)
CODE_SUM_ELEMENTS = 2_000_000

#: below this noise [DN] the rounding's Fourier series needs many terms: :meth:`Readout.code_moments` sums the codes
FOURIER_MIN_SIGMA_DN = 0.2


def rounded_normal_moments(mean, sigma):
    """The mean and variance of rint(X), X ~ N(mean, sigma^2), from the sawtooth's Fourier series.

    With e(x) = x - rint(x) = sum_k (-1)^(k+1) sin(2 pi k x) / (pi k), g_k = exp(-2 pi^2 k^2 sigma^2) and
    Stein's lemma (E[X f(X)] = m E f + sigma^2 E f')::

        E rint X   = m - sum_k (-1)^(k+1) g_k sin(2 pi k m) / (pi k)
        E rint^2 X = m^2 + sigma^2 + 1/12 + sum_k (-1)^k g_k cos(2 pi k m) / (pi k)^2
                     - 2 sum_k (-1)^(k+1) g_k (m sin(2 pi k m) + 2 pi k sigma^2 cos(2 pi k m)) / (pi k)

    summed until g_k < 1e-13 (k <= 1.3 / sigma; for sigma >= 0.2 at most 7 terms).

    Parameters
    ----------
    mean, sigma : ndarray
        [DN] (sigma > 0).

    Returns
    -------
    mean, variance : ndarray
        [DN], [DN^2].
    """
    m, sd = np.asarray(mean, np.float64), np.asarray(sigma, np.float64)
    frac = m - np.floor(m)  # the series' phases from the fractional part (exact for large codes)
    bias, square, cross = np.zeros_like(m), np.zeros_like(m), np.zeros_like(m)
    for k in range(1, int(np.ceil(1.3 / float(np.min(sd)))) + 1):
        g = np.exp(-2.0 * np.pi**2 * k * k * sd * sd)
        sn, cs = np.sin(2.0 * np.pi * k * frac), np.cos(2.0 * np.pi * k * frac)
        sign = 1.0 if k % 2 else -1.0
        bias += sign * g * sn / (np.pi * k)
        square -= sign * g * cs / (np.pi * k) ** 2
        cross += sign * g * (frac * sn + 2.0 * np.pi * k * sd * sd * cs) / (np.pi * k)
    # moments of rint(X) - floor(m): the same variance, the mean shifted back
    mu = frac - bias
    var = frac * frac + sd * sd + 1.0 / 12.0 + square - 2.0 * cross - mu * mu
    return np.floor(m) + mu, np.maximum(var, 0.0)


def clipped_code_moments(mean, sigma, top: float):
    """The mean and variance of clip(rint(X), 0, top), X ~ N(mean, sigma^2), summed over the codes within 8 sigma
    (the ends taking the tails).

    Parameters
    ----------
    mean, sigma : ndarray
        [DN].
    top : float
        The top code [DN].

    Returns
    -------
    mean, variance : ndarray
        [DN], [DN^2].
    """
    m, sd = np.asarray(mean, np.float64).ravel(), np.maximum(np.asarray(sigma, np.float64).ravel(), 1e-12)
    out_m, out_v = np.empty_like(m), np.empty_like(m)
    width = int(np.ceil(16.0 * float(np.max(sd, initial=0.0)))) + 3
    step = max(1, CODE_SUM_ELEMENTS // width)
    for a in range(0, m.size, step):  # in blocks: width x pixels stays below CODE_SUM_ELEMENTS
        mm, ss = m[a:a + step, None], sd[a:a + step, None]
        lo = np.clip(np.floor(mm - 8.0 * ss), 0.0, top)
        codes = np.minimum(lo + np.arange(width)[None, :], top)
        # the cdf at each code's upper edge (the top code's: 1); a code's probability is the step below it
        cdf = np.where(codes >= top, 1.0, ndtr((codes + 0.5 - mm) / ss))
        p = np.diff(cdf, axis=1, prepend=np.where(lo <= 0.0, 0.0, ndtr((lo - 0.5 - mm) / ss)))
        mu = np.sum(p * codes, axis=1)
        out_m[a:a + step] = mu
        out_v[a:a + step] = np.maximum(np.sum(p * codes * codes, axis=1) - mu * mu, 0.0)
    return out_m.reshape(np.shape(mean)), out_v.reshape(np.shape(mean))


@dataclass(frozen=True)
class Readout:
    """The readout of one camera: its spec and its full well.

    Attributes
    ----------
    spec : ReadoutSpec
        The readout's parameters (``adc_bits`` set).
    full_well_e : float
        The full well [e-].
    """

    spec: ReadoutSpec
    full_well_e: float

    def __post_init__(self):
        if self.spec.adc_bits is None:
            raise ValueError("a readout needs an ADC: give adc_bits")
        if not (np.isfinite(self.full_well_e) and self.full_well_e > 0):
            raise ValueError(f"full well must be finite and > 0 e-, got {self.full_well_e}")

    @property
    def full_scale_v(self) -> float:
        """The ADC's input range [V] (default: the full well x the conversion gain)."""
        s = self.spec
        return s.adc_full_scale_v if s.adc_full_scale_v is not None else \
            self.full_well_e * s.conversion_gain_uv_per_e * 1e-6

    @property
    def dn_per_e(self) -> float:
        """The system gain K = conversion gain / LSB [DN/e-]."""
        lsb_v = self.full_scale_v / 2 ** self.spec.adc_bits
        return self.spec.conversion_gain_uv_per_e * 1e-6 / lsb_v

    @property
    def max_dn(self) -> int:
        """The ADC's top code, 2^bits - 1 [DN]."""
        return 2 ** self.spec.adc_bits - 1

    def electrons_out(self, charge, fp: FixedPattern):
        """The sense node's signal for a collected charge, noise-free: the non-linearity and the offsets.

        Parameters
        ----------
        charge : ndarray
            Collected charge [e-].
        fp : FixedPattern
            The camera's fixed pattern.

        Returns
        -------
        ndarray
            [e-].
        """
        q = np.asarray(charge, np.float64)
        return q * (1.0 + fp.beta * q / self.full_well_e) + fp.offset_e

    def expose(self, signal_e, dark_mean_e, read_sigma_e, fp: FixedPattern, rng: np.random.Generator):
        """One exposure's sense-node signal: Poisson photo-electrons (with PRNU) and dark charge, the full well, the
        non-linearity and offsets, Gaussian read noise.

        Parameters
        ----------
        signal_e : ndarray
            Mean photo-electrons of an ideal pixel [e-].
        dark_mean_e : float or ndarray
            Mean dark charge [e-].
        read_sigma_e : float or ndarray
            Read noise [e- rms].
        fp : FixedPattern
            The camera's fixed pattern.
        rng : numpy.random.Generator
            The frame's random numbers.

        Returns
        -------
        electrons : ndarray
            [e-].
        charge_saturated : ndarray of bool
            Pixels whose mean charge reaches the full well.
        """
        S = np.asarray(signal_e, np.float64) * fp.gain
        charge = rng.poisson(S) + rng.poisson(dark_mean_e, S.shape)
        noise = rng.normal(0.0, 1.0, S.shape) * read_sigma_e
        saturated = (S + dark_mean_e) >= self.full_well_e
        return self.electrons_out(np.minimum(charge, self.full_well_e), fp) + noise, saturated

    def digitize(self, electrons, fp: FixedPattern):
        """The ADC: digital numbers of the sense-node signal, dead pixels at the black level, hot ones at full scale,
        stuck ones at their code.

        Parameters
        ----------
        electrons : ndarray
            Sense-node signal [e-].
        fp : FixedPattern
            The camera's fixed pattern.

        Returns
        -------
        dn : ndarray
            Integer codes in [0, 2^bits - 1], as float64 [DN].
        adc_saturated : ndarray of bool
            Pixels at the top code.
        """
        dn = np.rint(self.spec.adc_offset_dn + self.dn_per_e * np.asarray(electrons, np.float64))
        dn = np.where(fp.dead, np.rint(self.spec.adc_offset_dn), dn)
        dn = np.where(fp.hot, self.max_dn, dn)
        dn = np.where(fp.stuck, fp.stuck_dn, dn)
        dn = np.clip(dn, 0, self.max_dn)
        return dn, dn >= self.max_dn

    def frame_moments_dn(self, signal_e, dark_mean_e, read_sigma_e, fp: FixedPattern):
        """A frame's code per pixel as a normal variable before the ADC rounds and clips it: its mean and spread, and
        where that describes it.

        The charge q ~ Poisson(mu), mu = g S + D, through e = q + c q^2 + o (c = beta / full well) has exactly
        (Poisson moments up to the fourth)::

            E e   = mu + c (mu^2 + mu) + o
            Var e = mu + 2 c (2 mu^2 + mu) + c^2 (4 mu^3 + 6 mu^2 + mu)   (+ the read noise's variance)

        and, its charge in thousands of electrons, is normal to a skewness below 1/sqrt(mu).

        Parameters
        ----------
        signal_e : ndarray
            Mean photo-electrons of an ideal pixel [e-].
        dark_mean_e : float or ndarray
            Mean dark charge [e-].
        read_sigma_e : float or ndarray
            Read noise [e- rms].
        fp : FixedPattern
            The camera's fixed pattern.

        Returns
        -------
        mean_dn, sigma_dn : ndarray
            The code's mean and standard deviation before rounding [DN].
        normal : ndarray of bool
            Pixels not defective (dead, hot, stuck) whose charge stays 6 sigma below the full well (the others'
            codes are a constant or a clipped mixture).
        """
        mu = np.asarray(signal_e, np.float64) * fp.gain + dark_mean_e
        c = fp.beta / self.full_well_e
        mean_e = mu + c * (mu * mu + mu) + fp.offset_e
        var_e = mu + 2.0 * c * (2.0 * mu * mu + mu) + c * c * (4.0 * mu**3 + 6.0 * mu * mu + mu) + \
            np.asarray(read_sigma_e, np.float64) ** 2
        k = self.dn_per_e
        normal = (mu + 6.0 * np.sqrt(mu) < self.full_well_e) & ~fp.defective
        return self.spec.adc_offset_dn + k * mean_e, k * np.sqrt(var_e), normal

    def code_moments(self, mean_dn, sigma_dn):
        """The mean and variance of the ADC's code clip(rint(X), 0, top) for a normal X ~ N(mean_dn, sigma_dn^2).

        Three regimes, each exact for the normal X: where sigma >= 1 DN and the range's ends lie beyond 6 sigma the
        rounding is dithered (its error uniform on (-1/2, 1/2) and uncorrelated with X to ~exp(-2 pi^2 sigma^2) <
        3e-9 DN): X's mean and sigma^2 + 1/12; for 0.2 <= sigma < 1 the sawtooth's Fourier series
        (:func:`rounded_normal_moments`); below 0.2 DN or with an end within reach the sum over the codes
        (:func:`clipped_code_moments`).

        Parameters
        ----------
        mean_dn, sigma_dn : ndarray
            X's mean and standard deviation [DN].

        Returns
        -------
        mean, variance : ndarray
            [DN], [DN^2].
        """
        m, sd = np.broadcast_arrays(np.asarray(mean_dn, np.float64), np.asarray(sigma_dn, np.float64))
        top = float(self.max_dn)
        mean, var = m.copy(), sd * sd + 1.0 / 12.0
        ends = (m - 6.0 * sd < 0.0) | (m + 6.0 * sd > top - 0.5)
        summed = ends | (sd < FOURIER_MIN_SIGMA_DN)
        fourier = ~summed & (sd < 1.0)
        for mask, fn in ((fourier, rounded_normal_moments), (summed, lambda a, b: clipped_code_moments(a, b, top))):
            if mask.any():
                mean[mask], var[mask] = fn(m[mask], sd[mask])
        return mean, var

    def averaged_dn(self, code_mean, code_var, n: int, rng: np.random.Generator):
        """The mean of ``n`` frames' codes drawn from its moments: code_mean + N(0, code_var / n), one normal draw
        per pixel (:meth:`code_moments`; its mean and variance those of the average of ``n`` independent codes; its
        shape normal where the codes' is a 1/n lattice).

        Parameters
        ----------
        code_mean, code_var : ndarray
            :meth:`code_moments` [DN], [DN^2].
        n : int
            Frames averaged [1].
        rng : numpy.random.Generator
            The draw's random numbers.

        Returns
        -------
        ndarray
            [DN].
        """
        sd = np.sqrt(np.asarray(code_var, np.float64) / int(n))
        return np.clip(code_mean + sd * rng.standard_normal(np.shape(code_mean)), 0.0, float(self.max_dn))

    def expected_dn(self, signal_e, dark_mean_e, fp: FixedPattern):
        """The noise-free mean of a frame (no Poisson, no read noise, no quantisation rounding), clipped to the ADC's
        range: what the calibration and the characterisation measure on average.

        Parameters
        ----------
        signal_e : ndarray
            Mean photo-electrons of an ideal pixel [e-].
        dark_mean_e : float or ndarray
            Mean dark charge [e-].
        fp : FixedPattern
            The camera's fixed pattern.

        Returns
        -------
        ndarray
            [DN].
        """
        q = np.minimum(np.asarray(signal_e, np.float64) * fp.gain + dark_mean_e, self.full_well_e)
        dn = self.spec.adc_offset_dn + self.dn_per_e * self.electrons_out(q, fp)
        dn = np.where(fp.dead, self.spec.adc_offset_dn, dn)
        dn = np.where(fp.hot, self.max_dn, dn)
        dn = np.where(fp.stuck, fp.stuck_dn, dn)
        return np.clip(dn, 0, self.max_dn)
