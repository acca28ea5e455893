"""Applying a real, even MTF to Dr.Jit image stacks with numpy FFTs, differentiably.

Dr.Jit has no FFT.  :func:`apply_mtf` wraps pad -> FFT -> x MTF -> inverse FFT ->
crop in a ``dr.CustomOp``.  For a real MTF that is even in frequency the kernel
is real and symmetric, so the operator is self-adjoint: the backward (and
forward-mode) pass applies the same operation to the gradient.  Images are
zero-padded to at least twice their size (next 5-smooth length) so the
circular convolution of the FFT does not wrap; subtract a uniform background
first (MTF(0) = 1 passes it through unchanged) to avoid dark borders.

Units: whatever the image has (the operator is dimensionless).
"""
from __future__ import annotations

import numpy as np
import scipy.fft as sfft

from mitsuba_ir.kernel.fft import apply_mtf_dr


def padded_size(n: int, support: int | None = None) -> int:
    """FFT length >= 2 n (or n + support), 5-smooth.

    Parameters
    ----------
    n : int
        The image's side [px].
    support : int, optional
        The kernel's support [px].

    Returns
    -------
    int
        The FFT length [px].
    """
    want = 2 * n if support is None else n + support
    return sfft.next_fast_len(want, real=True)


def _apply_np(x: np.ndarray, mtf: np.ndarray, pad: tuple, crop: bool = True) -> np.ndarray:
    """x: (K, H, W); mtf: (K, Py, Px//2+1) real on the rfft2 grid of the padded size ``pad``."""
    K, H, W = x.shape
    spec = sfft.rfft2(x, s=pad, axes=(1, 2), workers=-1)
    out = sfft.irfft2(spec * mtf, s=pad, axes=(1, 2), workers=-1)
    return out[:, :H, :W] if crop else out


def rfft_frequencies(pad: tuple, dx_m: float):
    """(fx, fy) [cycles/m] on the rfft2 grid of a padded (Py, Px) image with pixel dx_m.

    Parameters
    ----------
    pad : tuple of int
        The padded image's (Py, Px) [px].
    dx_m : float
        The pixel pitch [m].

    Returns
    -------
    fx, fy : ndarray
        The frequencies [cycles/m].
    """
    fy = np.fft.fftfreq(pad[0], d=dx_m)
    fx = np.fft.rfftfreq(pad[1], d=dx_m)
    return np.meshgrid(fx, fy, indexing="xy")


def apply_mtf(img, mtf_fn, dx_m: float, keep_padding: bool = False):
    """Blur a (K, H, W) Dr.Jit tensor (or numpy array) bin by bin with MTF_k.

    ``mtf_fn(k, fx, fy)`` returns the real, even MTF of bin k on frequency arrays [cycles/m].
    Returns the same type as ``img``; differentiable through Dr.Jit AD.  ``keep_padding``
    (numpy input only) returns the whole padded result, whose sum equals the input's.

    Parameters
    ----------
    img : ndarray or Dr.Jit tensor, shape (K, H, W)
        The image [any unit].
    mtf_fn : callable
        ``mtf_fn(k, fx, fy)`` -> MTF [1] on frequencies [cycles/m].
    dx_m : float
        The pixel pitch [m].
    keep_padding : bool
        Return the whole padded result (NumPy only).

    Returns
    -------
    ndarray or Dr.Jit tensor
        The blurred image [unit of img].
    """
    shape = tuple(img.shape)
    K, H, W = shape
    pad = (padded_size(H), padded_size(W))
    fx, fy = rfft_frequencies(pad, dx_m)
    mtf = np.stack([np.asarray(mtf_fn(k, fx, fy), np.float64) for k in range(K)])
    if isinstance(img, np.ndarray):
        return _apply_np(img.astype(np.float64), mtf, pad, crop=not keep_padding)

    return apply_mtf_dr(img, mtf, pad, _apply_np)


#: Zero padding beyond the target's support [render pixels]: wrapped-around PSF tails come from
#: >= this plus the crop size away (>= 160 FPA pixels for the default scenes).
SUPPORT_MARGIN_PX = 256


def support_padding(image) -> tuple:
    """FFT size (Py, Px) for blurring the frame when everything but a uniform background lies in the
    render's crop window (``mitsubaIR.crop``: the target plus a margin): frame + crop + margin,
    so no wrapped copy of the source lands within ``SUPPORT_MARGIN_PX`` + crop of the frame; the
    generic rule (:func:`padded_size`) is 2 x the frame.

    Parameters
    ----------
    image : SpectralImage
        The render (its crop window).

    Returns
    -------
    tuple of int
        The FFT size (Py, Px) [px].
    """
    K, H, W = image.shape
    crop = list(image.header.crop or (0, 0, W, H))
    cw, ch = (crop[2], crop[3]) if crop[2] > 0 else (W, H)
    return (min(sfft.next_fast_len(H + ch + SUPPORT_MARGIN_PX, real=True), sfft.next_fast_len(2 * H, real=True)),
            min(sfft.next_fast_len(W + cw + SUPPORT_MARGIN_PX, real=True), sfft.next_fast_len(2 * W, real=True)))
