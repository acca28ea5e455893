"""The camera model: one construction of the radiance -> electrons chain for every user of it.

A render is seen through one camera: the scenario's optics, a detector material at the scenario's operating
temperature and thickness, the image distance of the render's range (Gaussian lens equation), an integration time.
:class:`CameraModel` holds these, built once from (render header, detector, integration time, scenario), and gives
the chain's weights and its noise:

* :meth:`CameraModel.image_gain` -- image-plane irradiance per at-aperture radiance [sr] per bin
  (:func:`mitsuba_ir.camera.signal.image_gain`, thesis eq. 3.31);
* :meth:`CameraModel.electron_rate` / :meth:`CameraModel.photon_rate` -- electrons (photons) per second per render
  pixel per image-plane irradiance (:func:`mitsuba_ir.camera.signal.signal_weight`, eq. 3.32, with and without QE);
* :meth:`CameraModel.noise` -- the seven noise terms for a signal (:func:`mitsuba_ir.camera.noise.noise_terms`);
* :meth:`CameraModel.frame` -- a seeded noisy frame clipped at the full well;
* :meth:`CameraModel.mtf` -- the camera's MTF on a frequency grid: the optics' (diffraction x turbulence x jitter)
  times the line of sight's motion during the exposure (smear, jitter from a PSD: :mod:`mitsuba_ir.camera.temporal`),
  the one MTF every path uses (the camera command, the retrievals' forward operator, the SNR study).

The camera command (:func:`mitsuba_ir.camera.pipeline.run_camera`), the retrievals' forward operator
(:class:`mitsuba_ir.analysis.forward.CameraOperator`) and two-band model
(:class:`mitsuba_ir.analysis.retrieval.BandModel`), the SNR study, the thesis-method baseline and the sequences
all build their camera here (``tests/unit/test_architecture.py`` checks that nothing else builds a detector or
an image distance).

Units: SI (m, s, K); radiance W/(m^2 sr nm) as the spectral EXR stores it; signals in electrons.
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass

import numpy as np

from mitsuba_ir.camera import temporal
from mitsuba_ir.camera.detectors import Detector
from mitsuba_ir.camera.detectors import detector as _named_detector
from mitsuba_ir.camera.mtf import radial_mtf_stack
from mitsuba_ir.camera.noise import noise_terms
from mitsuba_ir.camera.readout import FixedPattern, Readout, fixed_pattern
from mitsuba_ir.camera.signal import image_gain, signal_weight
from mitsuba_ir.config.motion import Motion
from mitsuba_ir.config.optics import Optics
from mitsuba_ir.config.readout import ReadoutSpec
from mitsuba_ir.config.scenario import CAMERA_INTEGRATION_TIME_S, DEFAULT, Scenario
from mitsuba_ir.physics.analytic import image_distance

#: the relative difference between the render header's focal length and the camera's above which they are not one
#: camera (the header stores it as a float32 EXR attribute: 6e-8 relative rounding)
FOCAL_LENGTH_RTOL = 1e-6

#: the noise terms a frame draws as Gaussian read noise (the photon and dark terms are its Poisson draws)
READ_NOISE_NAMES = ("johnson", "transfer", "fat_zero", "ktc", "preamp")


class SaturationWarning(UserWarning):
    """Some FPA pixels reach the full-well capacity."""


def camera_detector(detector, scenario: Scenario | None = None) -> Detector:
    """``detector`` as a :class:`~mitsuba_ir.camera.detectors.Detector`: a name (``insb``, ``hgcdte``, ``mct``)
    becomes the material at the scenario's operating temperature and detector thickness; a Detector is kept.

    Parameters
    ----------
    detector : str or Detector
        A registered name, or a Detector (kept).
    scenario : Scenario, optional
        Its operating temperature and thickness (default Table 4.1).

    Returns
    -------
    Detector
    """
    if isinstance(detector, Detector):
        return detector
    sc = scenario or DEFAULT
    return _named_detector(detector, sc.operating_temperature_k, sc.detector_thickness_m)


@dataclass(frozen=True)
class CameraModel:
    """The camera a render is seen through (see the module docstring).

    optics: the telescope; detector: the FPA's material; scenario: the Table 4.1 values (pixel pitch, noise
    constants, full well); range_m: the render's object distance [m]; integration_time_s: tau [s]; readout: the
    array's ADC, fixed pattern and calibration (:class:`~mitsuba_ir.config.readout.ReadoutSpec`; None or an ideal
    spec: the thesis' array, frames in electrons); motion: the line of sight's motion during a frame
    (:class:`~mitsuba_ir.config.motion.Motion`; None: a still line of sight)."""

    optics: Optics
    detector: Detector
    scenario: Scenario
    range_m: float
    integration_time_s: float = CAMERA_INTEGRATION_TIME_S
    readout: ReadoutSpec | None = None
    motion: Motion | None = None

    def __post_init__(self):
        t = self.integration_time_s
        if not (isinstance(t, (int, float)) and math.isfinite(t) and t > 0):
            raise ValueError(f"integration time must be finite and > 0 s, got {t}")
        if not (math.isfinite(self.range_m) and self.range_m > 0):
            raise ValueError(f"range must be finite and > 0 m, got {self.range_m}")

    @classmethod
    def for_header(cls, header, detector="insb", integration_time_s: float = CAMERA_INTEGRATION_TIME_S,
                   scenario: Scenario | None = None, optics: Optics | None = None,
                   readout: ReadoutSpec | None = None, motion: Motion | None = None) -> CameraModel:
        """The camera for a render with :class:`~mitsuba_ir.io.header.RenderHeader` ``header`` (its range):
        ``detector`` a name or a Detector, ``optics`` default the scenario's. A render made for another focal length
        than the optics' (the header's ``focal_length_m``: its object-plane pixel is pitch / f x range) would be
        imaged at the wrong scale: ValueError naming both.

        Parameters
        ----------
        header : RenderHeader
            The render's header (its range).
        detector : str or Detector
            The detector.
        integration_time_s : float
            Integration time [s].
        scenario : Scenario, optional
            The scenario (default Table 4.1).
        optics : Optics, optional
            The optics (default: the scenario's).
        readout : ReadoutSpec, optional
            The array's readout (default: the ideal array).
        motion : Motion, optional
            The line of sight's motion (default: still).

        Returns
        -------
        CameraModel
        """
        sc = scenario or DEFAULT
        opt = optics if optics is not None else sc.optics()
        f_render = header.focal_length_m
        if f_render is not None and abs(f_render / opt.focal_length_m - 1) > FOCAL_LENGTH_RTOL:
            raise ValueError(f"the render was made for a focal length of {f_render:g} m, the camera's optics have "
                             f"{opt.focal_length_m:g} m: render the scene for the camera (or give the camera that "
                             "focal length)")
        return cls(opt, camera_detector(detector, sc), sc, float(header.range_m), float(integration_time_s), readout,
                   motion)

    @classmethod
    def for_image(cls, image, detector="insb", integration_time_s: float = CAMERA_INTEGRATION_TIME_S,
                  scenario: Scenario | None = None, optics: Optics | None = None,
                  readout: ReadoutSpec | None = None, motion: Motion | None = None) -> CameraModel:
        """:meth:`for_header` of a :class:`~mitsuba_ir.io.spectral_exr.SpectralImage`'s header.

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
        optics : Optics, optional
            The optics.
        readout : ReadoutSpec, optional
            The array's readout.
        motion : Motion, optional
            The line of sight's motion.

        Returns
        -------
        CameraModel
        """
        return cls.for_header(image.header, detector, integration_time_s, scenario, optics, readout, motion)

    def with_readout(self, readout: ReadoutSpec | None) -> CameraModel:
        """The same camera with another readout.

        Parameters
        ----------
        readout : ReadoutSpec or None
            The readout (None: the ideal array).

        Returns
        -------
        CameraModel
        """
        return dataclasses.replace(self, readout=readout)

    def with_motion(self, motion: Motion | None) -> CameraModel:
        """The same camera with another line-of-sight motion.

        Parameters
        ----------
        motion : Motion or None
            The motion (None: still).

        Returns
        -------
        CameraModel
        """
        return dataclasses.replace(self, motion=motion)

    def mtf(self, lam_m, fx, fy) -> np.ndarray:
        """The camera's MTF per bin on a frequency grid: the optics' radial table
        (:func:`~mitsuba_ir.camera.mtf.radial_mtf_stack`) times the motion's OTF during this integration time
        (:func:`~mitsuba_ir.camera.temporal.motion_mtf`: the smear's signed sinc, the within-exposure jitter's
        Gaussian).

        Parameters
        ----------
        lam_m : ndarray, shape (K,)
            Bin centres [m].
        fx, fy : ndarray
            Frequencies [cycles/m] (an rfft2 grid or any broadcastable pair).

        Returns
        -------
        ndarray, shape (K, ...)
            The MTF [1] (signed where a smear's sinc is negative).
        """
        m = radial_mtf_stack(np.atleast_1d(np.asarray(lam_m, float)), fx, fy, self.optics)
        moved = temporal.motion_mtf(self.motion, fx, fy, self.optics.focal_length_m, self.integration_time_s)
        return m if np.ndim(moved) == 0 else m * moved[None]

    @property
    def rolling(self) -> bool:
        """Whether a rolling shutter shifts this camera's rows (a row time and a line-of-sight rate)."""
        return self.motion is not None and self.motion.rolling

    @property
    def digital(self) -> Readout | None:
        """The array's ADC and its full well (:class:`~mitsuba_ir.camera.readout.Readout`), None without an ADC."""
        if self.readout is None or self.readout.adc_bits is None:
            return None
        return Readout(self.readout, float(self.scenario.full_well_e))

    def fixed_pattern(self, shape: tuple) -> FixedPattern:
        """The array's seeded fixed pattern (all ones and zeros for the ideal array).

        Parameters
        ----------
        shape : tuple of int
            (rows, columns) of the FPA.

        Returns
        -------
        FixedPattern
        """
        return fixed_pattern(self.readout or ReadoutSpec(), shape)

    def read_sigma_e(self, noise: dict):
        """The read noise drawn as Gaussian: the non-Poisson terms of :meth:`noise` in quadrature.

        Parameters
        ----------
        noise : dict
            :meth:`noise`'s terms [e- rms].

        Returns
        -------
        ndarray
            [e- rms].
        """
        return np.sqrt(sum(noise[k] ** 2 for k in READ_NOISE_NAMES))

    def digital_frame(self, signal_e, noise: dict, dark_mean_e, seed: int, fp: FixedPattern | None = None):
        """A frame of the real array: the readout's exposure (PRNU, offsets, non-linearity, defects) and its ADC
        (:mod:`mitsuba_ir.camera.readout`), seeded by ``seed`` as :meth:`frame` is.

        Parameters
        ----------
        signal_e : ndarray
            Mean photo-electrons of an ideal pixel [e-].
        noise : dict
            :meth:`noise`'s terms [e- rms].
        dark_mean_e : float or ndarray
            Mean dark charge [e-].
        seed : int
            The random seed.
        fp : FixedPattern, optional
            The fixed pattern (default: :meth:`fixed_pattern` of the frame's shape).

        Returns
        -------
        dn : ndarray
            The raw digital frame [DN].
        electrons : ndarray
            The sense-node signal before the ADC [e-].
        saturated : ndarray of bool
            Pixels at the full well or the ADC's top code.
        """
        ro = self.digital
        if ro is None:
            raise ValueError("a digital frame needs an ADC: give the readout adc_bits (or a camera preset)")
        fp = fp if fp is not None else self.fixed_pattern(np.shape(signal_e))
        e, charge_sat = ro.expose(signal_e, dark_mean_e, self.read_sigma_e(noise), fp, np.random.default_rng(seed))
        dn, adc_sat = ro.digitize(e, fp)
        return dn, e, (charge_sat | adc_sat) & ~fp.dead

    def with_integration_time(self, integration_time_s: float) -> CameraModel:
        """The same camera at another integration time [s].

        Parameters
        ----------
        integration_time_s : float
            Integration time [s].

        Returns
        -------
        CameraModel
        """
        return dataclasses.replace(self, integration_time_s=float(integration_time_s))

    @property
    def image_distance_m(self) -> float:
        """s_img [m]: the focal plane's distance behind the lens for the render's range (eq. 3.1)."""
        return image_distance(self.optics.focal_length_m, self.range_m)

    def image_gain(self, lam_m) -> np.ndarray:
        """(K,) image-plane irradiance per at-aperture radiance [sr] at wavelengths ``lam_m`` [m].

        Parameters
        ----------
        lam_m : ndarray, shape (K,)
            Wavelengths [m].

        Returns
        -------
        ndarray, shape (K,)
            The gain [sr].
        """
        return image_gain(self.optics, lam_m, self.image_distance_m)

    def electron_rate(self, lam_m, dlam_nm, dx_m: float) -> np.ndarray:
        """(K,) electrons per second per render pixel of side ``dx_m`` [m] per image-plane irradiance
        [W/(m^2 nm)], bins at ``lam_m`` [m] of width ``dlam_nm`` [nm], the detector's QE included.

        Parameters
        ----------
        lam_m : ndarray, shape (K,)
            Bin centres [m].
        dlam_nm : float or ndarray
            Bin widths [nm].
        dx_m : float
            The render pixel's side in the image plane [m].

        Returns
        -------
        ndarray, shape (K,)
            [e- s-1 per (W m-2 nm-1)].
        """
        return signal_weight(lam_m, dlam_nm, dx_m, self.detector.quantum_efficiency(lam_m))

    def photon_rate(self, lam_m, dlam_nm, dx_m: float) -> np.ndarray:
        """(K,) photons per second per render pixel per image-plane irradiance (:meth:`electron_rate` without QE).

        Parameters
        ----------
        lam_m : ndarray, shape (K,)
            Bin centres [m].
        dlam_nm : float or ndarray
            Bin widths [nm].
        dx_m : float
            The render pixel's side [m].

        Returns
        -------
        ndarray, shape (K,)
            [photons s-1 per (W m-2 nm-1)].
        """
        return signal_weight(lam_m, dlam_nm, dx_m)

    def noise(self, signal_e, table_cutoffs: bool = False) -> dict:
        """The seven noise terms [e- rms], ``total`` and ``dark_current_e_s`` for mean signal(s) ``signal_e`` [e-]
        at this camera's integration time (:func:`mitsuba_ir.camera.noise.noise_terms`).

        Parameters
        ----------
        signal_e : float or ndarray
            Mean signal [e-].
        table_cutoffs : bool
            Dark current from Table 4.1's cutoff wavelengths.

        Returns
        -------
        dict of str to ndarray
            The terms [e- rms], ``total`` [e- rms], ``dark_current_e_s`` [e- s-1].
        """
        return noise_terms(signal_e, self.integration_time_s, self.detector, self.scenario, table_cutoffs)

    def frame(self, signal_e, noise: dict, dark_mean_e, seed: int):
        """(noisy frame [e-], saturated mask) of mean signals ``signal_e`` [e-] with ``noise`` (:meth:`noise`'s
        terms): Poisson signal and dark charge (mean ``dark_mean_e``), Gaussian read noise (the other terms in
        quadrature), seeded by ``seed``, clipped at the scenario's full well (a :class:`SaturationWarning` counting
        the pixels that reach it).

        Parameters
        ----------
        signal_e : ndarray
            Mean signal [e-].
        noise : dict
            :meth:`noise`'s terms [e- rms].
        dark_mean_e : float or ndarray
            Mean dark charge [e-].
        seed : int
            The random seed.

        Returns
        -------
        frame : ndarray
            The noisy frame [e-].
        saturated : ndarray of bool
            Pixels at the full well.
        """
        S = signal_e
        rng = np.random.default_rng(seed)
        read = self.read_sigma_e(noise)
        frame = rng.poisson(S) + rng.poisson(dark_mean_e, S.shape) + rng.normal(0.0, 1.0, S.shape) * read
        full_well = float(self.scenario.full_well_e)
        if not (math.isfinite(full_well) and full_well > 0):
            raise ValueError(f"full well must be finite and > 0 e-, got {full_well}")
        saturated = (S + dark_mean_e) >= full_well
        frame = np.minimum(frame, full_well)
        n_sat = int(np.count_nonzero(saturated))
        if n_sat:
            warnings.warn(f"{n_sat} of {saturated.size} FPA pixels saturate: mean charge up to "
                          f"{float(np.max(S + dark_mean_e)):.3g} e- reaches the full well {full_well:.3g} e- at tau = "
                          f"{self.integration_time_s:g} s; their frame values are clipped and flagged in 'saturated'",
                          SaturationWarning, stacklevel=3)
        return frame, saturated
