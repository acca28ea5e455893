"""Modulation transfer functions on the image plane (thesis section 3.3, eqs. 2.29, 3.26-3.30).

Spatial frequencies are in **cycles per metre in the image plane**, wavelengths
and lengths in m.  Every MTF here is real and even in frequency, so applying
it is a real, symmetric convolution (see :mod:`mitsuba_ir.camera.fftconv`).

- :func:`optical_mtf` -- diffraction-limited OTF of a circular aperture with a
  central obscuration, closed form (O'Neill, J. Opt. Soc. Am. 46, 285 (1956));
  cutoff 1/(lambda F#) (eq. 2.29).
- :func:`optical_mtf_numerical` -- the thesis' route (eqs. 3.26-3.27): the
  autocorrelation of the sampled pupil, |FF{|FF{P}|^2}|, normalised at 0; an
  area-weighted (anti-aliased) pupil and Q = grid / pupil >= 2 are required,
  and a PSF truncated to a finite field biases the result (it is the
  autocorrelation of a *windowed* pupil transform).
- :func:`detector_mtf`, :func:`sampling_mtf` -- pixel footprint and sampling
  footprint, |sinc| (eqs. 3.28-3.29, 100 % fill factor: equal).
- :func:`turbulence_mtf` -- Fried's long-exposure MTF exp[-3.44 (lambda f nu / r0)^(5/3)]
  (short exposure optional); r0 = 0.25 m (thesis 3.3.4).  The thesis gives r0 without a
  wavelength (its team's MTFs were "for many different wavelengths with r0 = 0.25 m"):
  by default r0 is the same at every wavelength; give ``r0_wavelength_m`` to scale
  r0 as lambda^(6/5) from that reference wavelength.
- :func:`jitter_mtf` -- Gaussian platform jitter exp(-2 pi^2 sigma^2 nu^2).
- :func:`system_mtf`, :func:`radial_mtf_stack` -- the optics' product (diffraction x turbulence x jitter, radial)
  for an :class:`~mitsuba_ir.config.optics.Optics`; the camera's whole MTF, with the line of sight's motion, is
  :meth:`mitsuba_ir.camera.model.CameraModel.mtf`.
"""
from __future__ import annotations

import math

import numpy as np

from mitsuba_ir.config.optics import Optics


def frequency_grid(n: int, dx_m: float):
    """(fx, fy) [cycles/m] of an n x n FFT grid with sample spacing dx_m (eqs. 3.3-3.5):
    df = 1/(n dx), Nyquist 1/(2 dx).

    Parameters
    ----------
    n : int
        Grid side [samples].
    dx_m : float
        Sample spacing [m].

    Returns
    -------
    fx, fy : ndarray
        Frequencies [cycles/m].
    """
    f = np.fft.fftfreq(n, d=dx_m)
    return np.meshgrid(f, f, indexing="xy")


def optical_mtf(nu, wavelength_m: float, f_number: float, obscuration_ratio: float = 0.0):
    """Closed-form diffraction OTF of an annular pupil (O'Neill 1956) at radial frequency nu [cycles/m].

    obscuration_ratio eps = D_obsc / D_opt in [0, 1).  Normalised: 1 at nu = 0, 0 from the
    cutoff nu_c = 1/(lambda F#) on.

    Parameters
    ----------
    nu : float or ndarray
        Radial frequency [cycles/m].
    wavelength_m : float
        Wavelength [m].
    f_number : float
        F-number [1].
    obscuration_ratio : float
        D_obsc / D_opt [1].

    Returns
    -------
    ndarray
        The MTF [1].
    """
    eps = float(obscuration_ratio)
    if not 0 <= eps < 1:
        raise ValueError(f"obscuration ratio must be in [0, 1), got {eps}")
    if not (wavelength_m > 0 and f_number > 0):
        raise ValueError("wavelength and F-number must be > 0")
    v = np.abs(np.asarray(nu, float)) * wavelength_m * f_number  # nu / nu_c

    def circ(u):
        u = np.clip(u, 0, 1)
        return (2 / math.pi) * (np.arccos(u) - u * np.sqrt(1 - u * u))

    A = np.where(v < 1, circ(v), 0.0)
    if eps == 0:
        return A
    B = np.where(v < eps, eps**2 * circ(v / eps), 0.0)
    lo, hi = (1 - eps) / 2, (1 + eps) / 2
    with np.errstate(invalid="ignore"):
        phi = np.arccos(np.clip((1 + eps**2 - 4 * v * v) / (2 * eps), -1, 1))
        Cmid = (2 * eps / math.pi) * np.sin(phi) + ((1 + eps**2) / math.pi) * phi \
            - (2 * (1 - eps**2) / math.pi) * np.arctan((1 + eps) / (1 - eps) * np.tan(phi / 2)) - 2 * eps**2
    Cc = np.where(v <= lo, -2 * eps**2, np.where(v < hi, Cmid, 0.0))
    return np.clip((A + B + Cc) / (1 - eps**2), 0.0, 1.0)


def annular_pupil(n: int, d_samples: float, obscuration_ratio: float, supersample: int = 8):
    """Area-weighted annular pupil on an n x n grid, outer diameter ``d_samples`` grid cells
    (each cell's value is the fraction of it inside the annulus).

    Parameters
    ----------
    n : int
        Grid side [cells].
    d_samples : float
        The pupil's outer diameter [cells].
    obscuration_ratio : float
        [1].
    supersample : int
        Sub-samples per cell and axis [1].

    Returns
    -------
    ndarray, shape (n, n)
        The area fraction of each cell inside the annulus [1].
    """
    s = supersample
    c = (np.arange(n * s) + 0.5) / s - n / 2
    X, Y = np.meshgrid(c, c, indexing="xy")
    r = np.hypot(X, Y)
    inside = (r <= d_samples / 2) & (r >= obscuration_ratio * d_samples / 2)
    return inside.reshape(n, s, n, s).mean(axis=(1, 3))


def _autocorr_mtf(obscuration_ratio, d_samples, q):
    n = int(round(q * d_samples))
    P = annular_pupil(n, d_samples, obscuration_ratio)
    psf = np.abs(np.fft.fft2(P)) ** 2
    otf = np.abs(np.fft.fft2(psf))
    otf /= otf[0, 0]
    return otf[0, : n // 2 + 1]


def optical_mtf_numerical(wavelength_m: float, f_number: float, obscuration_ratio: float,
                          d_samples: int = 192, q: float = 2.0, richardson: bool = True):
    """Thesis eqs. 3.26-3.27: |FF{ |FF{P}|^2 }| / value at 0, on a grid of n = q d_samples.

    Returns (nu [cycles/m] along +x, MTF) at pupil shifts of k cells, nu = k / d_samples x nu_c,
    k = 0..n/2.  The pixelated pupil edge leaves an O(1/d_samples) error (0.9/d_samples at
    low frequency); ``richardson`` removes it by also computing at 2 d_samples and returning
    2 M(2d) - M(d), an O(1/d^2) result.

    Parameters
    ----------
    wavelength_m : float
        Wavelength [m].
    f_number : float
        [1].
    obscuration_ratio : float
        [1].
    d_samples : int
        The pupil's diameter [cells].
    q : float
        Grid size over pupil size [1].
    richardson : bool
        Richardson extrapolation in 1/d_samples.

    Returns
    -------
    nu : ndarray
        Frequencies [cycles/m].
    mtf : ndarray
        The MTF [1].
    """
    if q < 2:
        raise ValueError("q (grid size / pupil diameter) must be >= 2 to avoid aliasing the autocorrelation")
    m = _autocorr_mtf(obscuration_ratio, d_samples, q)
    if richardson:
        m = 2 * _autocorr_mtf(obscuration_ratio, 2 * d_samples, q)[::2][: len(m)] - m
    k = np.arange(len(m))
    nu_c = 1.0 / (wavelength_m * f_number)
    return k / d_samples * nu_c, np.clip(m, 0.0, None)


def detector_mtf(fx, fy, w_m: float):
    """|sinc(fx w)| |sinc(fy w)| (eq. 3.28), w = pixel width [m]; zero at 1/w.

    Parameters
    ----------
    fx, fy : float or ndarray
        Frequencies [cycles/m].
    w_m : float
        Pixel width [m].

    Returns
    -------
    ndarray
        The MTF [1].
    """
    return np.abs(np.sinc(np.asarray(fx) * w_m)) * np.abs(np.sinc(np.asarray(fy) * w_m))


def sampling_mtf(fx, fy, x_samp_m: float, y_samp_m: float | None = None):
    """Sampling-footprint MTF (eq. 3.29; the printed denominator's f_X in the y factor is a
    typo for f_Y); equals :func:`detector_mtf` at 100 % fill factor.

    Parameters
    ----------
    fx, fy : float or ndarray
        Frequencies [cycles/m].
    x_samp_m : float
        Sampling pitch along x [m].
    y_samp_m : float, optional
        Along y [m] (default: as x).

    Returns
    -------
    ndarray
        The MTF [1].
    """
    y = x_samp_m if y_samp_m is None else y_samp_m
    return np.abs(np.sinc(np.asarray(fx) * x_samp_m)) * np.abs(np.sinc(np.asarray(fy) * y))


def turbulence_mtf(nu, wavelength_m: float, focal_length_m: float, r0_m: float = 0.25,
                   r0_wavelength_m: float | None = None, short_exposure: bool = False,
                   aperture_m: float | None = None, alpha: float = 1.0):
    """Fried's atmospheric MTF at image-plane frequency nu [cycles/m].

    Long exposure: exp[-3.44 (lambda f nu / r0)^(5/3)].  Short exposure multiplies the
    exponent by (1 - alpha (lambda f nu / D)^(1/3)) (alpha = 1 near field, 0.5 far field).
    With ``r0_wavelength_m``, r0 is given at that wavelength and scaled as lambda^(6/5).

    Parameters
    ----------
    nu : float or ndarray
        Image-plane frequency [cycles/m].
    wavelength_m : float
        Wavelength [m].
    focal_length_m : float
        Focal length [m].
    r0_m : float
        Fried's parameter [m].
    r0_wavelength_m : float, optional
        The wavelength at which r0 is given [m].
    short_exposure : bool
        The short-exposure form.
    aperture_m : float, optional
        The aperture's diameter [m] (short exposure).
    alpha : float
        The short-exposure factor [1].

    Returns
    -------
    ndarray
        The MTF [1].
    """
    if not r0_m > 0:
        raise ValueError(f"r0 must be > 0 m, got {r0_m}")
    r0 = r0_m * (wavelength_m / r0_wavelength_m) ** 1.2 if r0_wavelength_m else r0_m
    s = wavelength_m * focal_length_m * np.abs(np.asarray(nu, float))  # angular frequency x lambda [m]
    expo = 3.44 * (s / r0) ** (5 / 3)
    if short_exposure:
        if aperture_m is None:
            raise ValueError("short-exposure turbulence MTF needs aperture_m")
        expo = expo * np.clip(1 - alpha * (s / aperture_m) ** (1 / 3), 0, None)
    return np.exp(-expo)


def jitter_mtf(nu, sigma_m: float):
    """Gaussian jitter MTF exp(-2 pi^2 sigma^2 nu^2); sigma = rms image-plane jitter [m].

    Parameters
    ----------
    nu : float or ndarray
        Frequency [cycles/m].
    sigma_m : float
        RMS image-plane jitter [m].

    Returns
    -------
    ndarray
        The MTF [1].
    """
    return np.exp(-2 * math.pi**2 * sigma_m**2 * np.asarray(nu, float) ** 2)


def system_mtf(lam_m, fx, fy, optics: Optics, pixel_m: float | None = None, thesis_pixel_mtf: bool = False):
    """MTF_sys at wavelength lam_m on frequency arrays [cycles/m].

    Parameters
    ----------
    lam_m : float
        Wavelength [m].
    fx, fy : ndarray
        Frequencies [cycles/m].
    optics : Optics
        The optics.
    pixel_m : float, optional
        Pixel pitch [m] (the thesis' pixel MTF).
    thesis_pixel_mtf : bool
        Multiply by the detector and sampling MTFs.

    Returns
    -------
    ndarray
        MTF_sys [1].
    """
    nu = np.hypot(fx, fy)
    m = optical_mtf(nu, lam_m, optics.f_number, optics.obscuration_m / optics.aperture_m)
    if optics.turbulence != "none":
        m = m * turbulence_mtf(nu, lam_m, optics.focal_length_m, optics.r0_m, optics.r0_wavelength_m,
                                 short_exposure=optics.turbulence == "short", aperture_m=optics.aperture_m)
    if optics.jitter_rms_rad > 0:
        m = m * jitter_mtf(nu, optics.jitter_rms_rad * optics.focal_length_m)
    if thesis_pixel_mtf:
        m = m * detector_mtf(fx, fy, pixel_m) * sampling_mtf(fx, fy, pixel_m)
    return m


def radial_mtf_stack(lam_m, fx, fy, optics, n_table: int = 4096) -> np.ndarray:
    """(K, *fx.shape) MTF_opt x MTF_turb (x jitter) on an rfft2 grid, from a 1-D table in
    |nu| per bin (the MTF is radial: linear interpolation on ``n_table`` points, quadratically spaced; max error
    < 1e-5) -- a few times cheaper than evaluating the closed forms on the 2-D grid.

    Parameters
    ----------
    lam_m : ndarray, shape (K,)
        Bin centres [m].
    fx, fy : ndarray
        Frequencies [cycles/m].
    optics : Optics
        The optics.
    n_table : int
        Table nodes [1].

    Returns
    -------
    ndarray, shape (K, ...)
        The MTFs [1].
    """
    nu = np.hypot(fx, fy)
    grid = float(nu.max()) * np.linspace(0.0, 1.0, n_table) ** 2  # dense near 0: turbulence's nu^(5/3) cusp
    return np.stack([np.interp(nu, grid, system_mtf(lam, grid, np.zeros_like(grid), optics)) for lam in lam_m])
