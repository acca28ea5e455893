"""The readout of a real focal-plane array: its fixed pattern and its ADC, on the camera model's electrons.

A frame of a real array (:meth:`Readout.expose`, then :meth:`Readout.digitize`)::

    charge   = min(Poisson(g_ij S_ij) + Poisson(D), full well)       photo-electrons (PRNU: g_ij) and dark charge
    e_ij     = charge (1 + beta_ij charge / full well) + o_ij + n     non-linearity, offsets (DSNU, column, row), read
    DN_ij    = clip(rint(offset_DN + K e_ij), 0, 2^bits - 1)         the ADC; K = conversion gain / LSB [DN/e-]

with dead pixels reading the black level and hot pixels full scale. ``g``, ``beta``, ``o`` and the defect maps are the
camera's fixed pattern (:func:`fixed_pattern`): seeded by the spec's ``fpn_seed``, the same in every frame and
run, drawn in a fixed order so that changing one spread leaves the other maps as they were. With every flaw off the
charge is drawn exactly as :meth:`mitsuba_ir.camera.model.CameraModel.frame` draws it (the same seed, the same
numbers).

Units: electrons [e-], digital numbers [DN].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
    dead, hot : ndarray of bool
        Defective pixels.
    """

    gain: np.ndarray
    offset_e: np.ndarray
    beta: np.ndarray
    dead: np.ndarray
    hot: np.ndarray

    @property
    def defective(self) -> np.ndarray:
        """Dead or hot."""
        return self.dead | self.hot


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
    gain = np.maximum(1.0 + spec.prnu_percent / 100.0 * n_gain, 0.0)
    offset = spec.dsnu_e * n_off + spec.column_offset_e * n_col[None, :] + spec.row_offset_e * n_row[:, None]
    beta = (spec.nonlinearity_percent + spec.nonlinearity_spread_percent * n_beta) / 100.0
    dead = u < spec.dead_pixel_rate
    hot = (u >= spec.dead_pixel_rate) & (u < spec.dead_pixel_rate + spec.hot_pixel_rate)
    for r, c, kind in spec.defects:  # a measured defect map, on top of the rates
        if not (r < h and c < w):
            raise ValueError(f"readout defects: pixel ({r}, {c}) lies outside the {h} x {w} FPA")
        dead[r, c], hot[r, c] = kind == "dead", kind == "hot"
    return FixedPattern(gain, offset, beta, dead, hot)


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
        """The ADC: digital numbers of the sense-node signal, dead pixels at the black level, hot ones at full scale.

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
        dn = np.clip(dn, 0, self.max_dn)
        return dn, dn >= self.max_dn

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
        return np.clip(dn, 0, self.max_dn)
