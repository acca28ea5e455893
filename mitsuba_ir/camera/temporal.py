"""What the line of sight's motion does to a frame (the motion itself: :class:`mitsuba_ir.config.motion.Motion`).

* **Smear**: a constant line-of-sight rate omega [rad/s] moves the image by v = omega f [m/s] on the focal plane; the
  exposure (tau, centred on the frame's time) averages the moving image, a convolution with a box of length
  a = v tau along the motion, whose OTF is sinc(a . nu) (sin(pi x)/(pi x), real and signed) -- the smear MTF.
* **Jitter from a PSD**: a stationary line-of-sight angle theta(t) with one-sided PSD S(f) [rad^2/Hz] has variance
  int S df. The frame sees its exposure average, whose variance is int S(f) sinc^2(f tau) df (the box average's
  transfer function): that part moves the image from frame to frame; the rest, int S(f) (1 - sinc^2(f tau)) df, is
  the mean variance about that average within the exposure, a Gaussian blur (:func:`~mitsuba_ir.camera.mtf.jitter_mtf`)
  of rms sqrt(within) f on the focal plane (the Gaussian form is exact for a Gaussian process and the usual
  approximation of it otherwise). The two parts add up to the PSD's integral exactly.
* **Rolling shutter**: row R is exposed at t_R = (R - (n_rows - 1)/2) x row time, so with a rate its image is shifted
  by v t_R: a vertical edge leans by v x row time per row; the shift is applied to each row's evaluation of the
  blurred image's spectrum (:func:`shifted_rows`), before the pixels integrate it.
"""
from __future__ import annotations

import numpy as np
import scipy.fft as sfft

from mitsuba_ir.config.motion import Motion

#: most nodes of the fine frequency grid of :func:`jitter_split`
_MAX_NODES = 2_000_000


def smear_vector_m(motion: Motion, focal_length_m: float, integration_time_s: float) -> tuple:
    """The smear on the focal plane during one exposure: rate x focal length x integration time, per axis.

    Parameters
    ----------
    motion : Motion
        The line of sight's motion.
    focal_length_m : float
        [m].
    integration_time_s : float
        [s].

    Returns
    -------
    tuple of float
        (a_x, a_y) [m].
    """
    wx, wy = motion.los_rate_rad_s
    return wx * focal_length_m * integration_time_s, wy * focal_length_m * integration_time_s


def smear_mtf(fx, fy, ax_m: float, ay_m: float):
    """The OTF of a uniform smear by the vector (ax_m, ay_m): sinc(fx a_x + fy a_y), real and signed (the box is
    centred on the frame's time).

    Parameters
    ----------
    fx, fy : ndarray
        Frequencies [cycles/m].
    ax_m, ay_m : float
        The smear vector [m].

    Returns
    -------
    ndarray
        The OTF [1].
    """
    return np.sinc(np.asarray(fx, float) * ax_m + np.asarray(fy, float) * ay_m)


def psd_variance(f_hz, s_rad2_hz) -> float:
    """The variance of a one-sided PSD, piecewise linear between its nodes: its trapezoid integral (exact).

    Parameters
    ----------
    f_hz : array_like
        Node frequencies [Hz].
    s_rad2_hz : array_like
        PSD at the nodes [rad^2 Hz-1].

    Returns
    -------
    float
        Variance per axis [rad^2].
    """
    f, s = np.asarray(f_hz, float), np.asarray(s_rad2_hz, float)
    return float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(f)))


def jitter_split(f_hz, s_rad2_hz, integration_time_s: float) -> tuple:
    """The PSD's variance split at the integration time: (within the exposure: the blur, between exposures: the
    frame-to-frame motion of the exposure average) [rad^2] per axis; their sum is :func:`psd_variance`.

    Parameters
    ----------
    f_hz : array_like
        Node frequencies [Hz].
    s_rad2_hz : array_like
        PSD at the nodes [rad^2 Hz-1].
    integration_time_s : float
        [s].

    Returns
    -------
    within_rad2 : float
        int S (1 - sinc^2(f tau)) df [rad^2].
    between_rad2 : float
        int S sinc^2(f tau) df [rad^2].
    """
    f, s = np.asarray(f_hz, float), np.asarray(s_rad2_hz, float)
    total = psd_variance(f, s)
    tau = float(integration_time_s)
    # sinc^2(f tau) oscillates with period 1/tau: 64 nodes per period resolve it (Simpson-like error ~1e-6)
    n = int(min(_MAX_NODES, max(4097, np.ceil((f[-1] - f[0]) * tau * 64) + 1)))
    g = np.union1d(np.linspace(f[0], f[-1], n), f)
    between = float(np.trapezoid(np.interp(g, f, s) * np.sinc(g * tau) ** 2, g))
    between = min(between, total)
    return total - between, between


def within_sigma_m(motion: Motion, focal_length_m: float, integration_time_s: float) -> float:
    """The rms focal-plane blur of the jitter within one exposure, per axis (0 without a PSD).

    Parameters
    ----------
    motion : Motion
        The line of sight's motion.
    focal_length_m : float
        [m].
    integration_time_s : float
        [s].

    Returns
    -------
    float
        [m].
    """
    if motion.jitter_psd_hz is None:
        return 0.0
    w, _ = jitter_split(motion.jitter_psd_hz, motion.jitter_psd_rad2_hz, integration_time_s)
    return float(np.sqrt(w)) * focal_length_m


def motion_mtf(motion: Motion | None, fx, fy, focal_length_m: float, integration_time_s: float):
    """The motion's OTF on a frequency grid: the smear's sinc times the within-exposure jitter's Gaussian (1 where the
    line of sight does not move).

    Parameters
    ----------
    motion : Motion or None
        The line of sight's motion.
    fx, fy : ndarray
        Frequencies [cycles/m].
    focal_length_m : float
        [m].
    integration_time_s : float
        [s].

    Returns
    -------
    ndarray or float
        The OTF [1] (the scalar 1.0 without motion).
    """
    if motion is None or not motion.moves:
        return 1.0
    out = np.ones(np.broadcast_shapes(np.shape(fx), np.shape(fy)))
    sig = within_sigma_m(motion, focal_length_m, integration_time_s)
    if sig > 0:
        out = out * np.exp(-2 * np.pi**2 * sig**2 * (np.asarray(fx, float) ** 2 + np.asarray(fy, float) ** 2))
    ax, ay = smear_vector_m(motion, focal_length_m, integration_time_s)
    if ax or ay:
        out = out * smear_mtf(fx, fy, ax, ay)
    return out


def los_series(f_hz, s_rad2_hz, times_s, integration_time_s: float, seed: int = 0) -> np.ndarray:
    """A seeded Gaussian line-of-sight record with the one-sided PSD S per axis, averaged over exposures of
    ``integration_time_s`` centred on ``times_s`` (0: the instantaneous angle): a random Fourier series
    sum_k sqrt(S_k sinc^2(f_k tau) df) (a_k cos 2 pi f_k t + b_k sin 2 pi f_k t), a, b standard normal, on the
    frequencies of a record twice the span (no wrap-around correlation), zero-mean. Uniformly spaced times are
    synthesised by an inverse FFT on a grid through them (fine enough that S is zero above its Nyquist frequency:
    no aliasing); other times by the series' direct sum.

    Parameters
    ----------
    f_hz : array_like
        Node frequencies [Hz].
    s_rad2_hz : array_like
        PSD at the nodes [rad^2 Hz-1].
    times_s : array_like
        Frame times [s].
    integration_time_s : float
        Exposure [s].
    seed : int
        Random seed.

    Returns
    -------
    ndarray, shape (n, 2)
        (x, y) angles [rad].
    """
    f, s = np.asarray(f_hz, float), np.asarray(s_rad2_hz, float)
    t = np.atleast_1d(np.asarray(times_s, float))
    out = np.zeros((t.size, 2))
    if t.size == 0:
        return out
    span = float(t.max() - t.min())
    step = np.diff(t)
    uniform = t.size > 1 and np.allclose(step, step[0], rtol=1e-9, atol=0) and step[0] > 0
    dt = step[0] / np.ceil(4.0 * f[-1] * step[0]) if uniform else 1.0 / (4.0 * f[-1])
    n = int(sfft.next_fast_len(max(64, int(np.ceil(2 * (span + dt) / dt))), real=True))
    if uniform and n > 2**25 or not uniform and t.size * n > 2**31:
        raise ValueError(f"jitter record of {n} samples (PSD up to {f[-1]:g} Hz over {span:g} s) is too long; "
                         "give the PSD a lower last frequency or fewer frames")
    fk = np.arange(n // 2 + 1) / (n * dt)
    pk = np.interp(fk, f, s, left=0.0, right=0.0) * np.sinc(fk * integration_time_s) ** 2
    pk[0] = 0.0  # zero-mean: a constant offset is the pointing, not the jitter
    if n % 2 == 0:
        pk[-1] = 0.0
    amp = np.sqrt(pk / (n * dt))  # sqrt(S df)
    rng = np.random.default_rng(seed)
    for axis in range(2):
        a, b = rng.standard_normal(fk.size), rng.standard_normal(fk.size)
        if uniform:  # x_m = sum_k amp (a cos + b sin) = irfft of (n/2) amp (a - i b)
            rec = sfft.irfft((n / 2) * amp * (a - 1j * b), n=n)
            out[:, axis] = rec[np.rint((t - t[0]) / dt).astype(int)]
        else:
            live = np.flatnonzero(amp)
            ph = 2 * np.pi * np.outer(t - t.min(), fk[live])
            out[:, axis] = np.cos(ph) @ (amp[live] * a[live]) + np.sin(ph) @ (amp[live] * b[live])
    return out


def rolling_shifts_m(motion: Motion, focal_length_m: float, n_rows: int) -> tuple:
    """Each FPA row's image shift under a rolling shutter: rate x focal length x (R - (n_rows - 1)/2) x row time.

    Parameters
    ----------
    motion : Motion
        The line of sight's motion.
    focal_length_m : float
        [m].
    n_rows : int
        FPA rows [1].

    Returns
    -------
    sx, sy : ndarray, shape (n_rows,)
        Shifts along x and y [m].
    """
    t = (np.arange(n_rows) - (n_rows - 1) / 2.0) * motion.row_time_s
    wx, wy = motion.los_rate_rad_s
    return wx * focal_length_m * t, wy * focal_length_m * t


def shifted_rows(acc: np.ndarray, keep: np.ndarray, mx: int, pad: tuple, dx_m: float, shape: tuple,
                 sx_m: np.ndarray, sy_m: np.ndarray) -> np.ndarray:
    """The real image whose unnormalised DFT on the padded grid ``pad`` is ``acc`` (rows ``keep`` in FFT order,
    rfft columns 0..mx; zero elsewhere), evaluated on the render grid's first ``shape`` = (H, W) pixels with row y
    shifted by (sx_m[y], sy_m[y]) [m]: an exact band-limited evaluation (a DFT in y at the shifted positions, a phase
    ramp and an inverse real FFT in x), the shift of a moving image I(x - s); rows shifted along x only (a rate
    along the rows) take an inverse FFT in y instead of the DFT.

    Parameters
    ----------
    acc : ndarray, shape (len(keep), mx + 1) or (B, len(keep), mx + 1)
        The spectrum (B spectra at once) [the image's unit x px^2].
    keep : ndarray of int
        Its rows' indices in FFT order on ``pad[0]``.
    mx : int
        Its last rfft column.
    pad : tuple of int
        The padded grid (Py, Px).
    dx_m : float
        Render pixel [m].
    shape : tuple of int
        (H, W) [px].
    sx_m, sy_m : ndarray, shape (H,)
        Each row's shift [m].

    Returns
    -------
    ndarray, shape (H, W) or (B, H, W)
        The shifted image.
    """
    a = np.asarray(acc)
    single = a.ndim == 2
    a = a[None] if single else a
    H, W = shape
    py, px = pad
    ky = np.where(keep <= py // 2, keep, keep - py).astype(float)
    along_rows = not np.any(sy_m)  # no shift down the columns: the rows themselves, by an inverse FFT in y
    if not along_rows:
        y = np.arange(H) - np.asarray(sy_m, float) / dx_m  # the shifted rows' positions [render px]
        ey = np.exp(2j * np.pi * np.outer(y, ky) / py) / py  # (H, n_ky)
    kx = np.arange(mx + 1)
    ph = np.exp(-2j * np.pi * np.outer(np.asarray(sx_m, float) / dx_m, kx) / px)  # (H, mx + 1)
    out = np.empty((a.shape[0], H, W))
    for b in range(a.shape[0]):
        if along_rows:
            col = np.zeros((py, mx + 1), complex)
            col[keep] = a[b]
            rows = sfft.ifft(col, axis=0, workers=-1)[:H] * ph
        else:
            rows = (ey @ a[b]) * ph  # (H, mx + 1): each row's x spectrum
        full = np.zeros((H, px // 2 + 1), complex)
        full[:, :mx + 1] = rows
        out[b] = sfft.irfft(full, n=px, axis=1, workers=-1)[:, :W]
    return out[0] if single else out
