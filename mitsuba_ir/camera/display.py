"""Display: automatic gain control (AGC) of a radiometric frame to 8 bits, as thermal cameras show their video (the
FLIR Tau 2 / Lepton modes): linear with tail rejection, and plateau histogram equalisation. The radiometric frames
(DN or electrons) stay the data; the 8-bit frames are for eyes (previews, GIFs, MP4).

Units: the input's (DN or e-); the output 0..255 [display counts].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: the AGC modes (``linear``: tail rejection; ``plateau``: plateau histogram equalisation)
AGC_MODES = ("linear", "plateau")


def agc_linear(frame, tail_percent: float = 0.5, limits: tuple | None = None) -> np.ndarray:
    """Linear AGC: the ``tail_percent`` darkest and brightest pixels clipped, the rest mapped linearly to 0..255.

    Parameters
    ----------
    frame : ndarray
        The frame [DN or e-].
    tail_percent : float
        Share of the pixels clipped at each end [%], in [0, 50).
    limits : tuple of float, optional
        Fixed (low, high) [the frame's unit] instead of the percentiles (one scale for a whole sequence).

    Returns
    -------
    ndarray of uint8
    """
    if not 0 <= tail_percent < 50:
        raise ValueError(f"AGC tail must be in [0, 50) %, got {tail_percent}")
    x = np.asarray(frame, np.float64)
    fin = x[np.isfinite(x)]
    if limits is None:
        lo, hi = (np.percentile(fin, [tail_percent, 100 - tail_percent]) if fin.size else (0.0, 1.0))
    else:
        lo, hi = (float(v) for v in limits)
    scale = 255.0 / (hi - lo) if hi > lo else 0.0
    y = np.clip((np.nan_to_num(x, nan=lo) - lo) * scale, 0, 255)
    return np.rint(y).astype(np.uint8)


def agc_plateau(frame, plateau: float | None = None, n_bins: int = 4096) -> np.ndarray:
    """Plateau histogram equalisation: the histogram of the frame's values, each bin's count capped at ``plateau``,
    its cumulative sum mapped to 0..255 (the plateau keeps a large uniform background from taking every grey level;
    with no cap, classical histogram equalisation).

    Parameters
    ----------
    frame : ndarray
        The frame [DN or e-].
    plateau : float, optional
        The cap on a bin's count [pixels] (default: 1 % of the pixels).
    n_bins : int
        Histogram bins over the frame's range [1].

    Returns
    -------
    ndarray of uint8
    """
    x = np.asarray(frame, np.float64)
    fin = np.isfinite(x)
    if not fin.any():
        return np.zeros(x.shape, np.uint8)
    lo, hi = float(x[fin].min()), float(x[fin].max())
    if hi <= lo:
        return np.zeros(x.shape, np.uint8)
    counts, edges = np.histogram(x[fin], bins=int(n_bins), range=(lo, hi))
    cap = plateau if plateau is not None else max(1.0, 0.01 * fin.sum())
    if not cap > 0:
        raise ValueError(f"AGC plateau must be > 0 pixels, got {plateau}")
    cdf = np.cumsum(np.minimum(counts, cap)).astype(np.float64)
    cdf /= cdf[-1]
    idx = np.clip(np.searchsorted(edges, np.where(fin, x, lo), side="right") - 1, 0, len(counts) - 1)
    return np.rint(255.0 * cdf[idx]).astype(np.uint8)


def agc(frame, mode: str = "plateau", **kw) -> np.ndarray:
    """8-bit display frame by one of :data:`AGC_MODES`.

    Parameters
    ----------
    frame : ndarray
        The frame [DN or e-].
    mode : str
        ``linear`` or ``plateau``.
    **kw
        The mode's own parameters.

    Returns
    -------
    ndarray of uint8
    """
    if mode == "linear":
        return agc_linear(frame, **kw)
    if mode == "plateau":
        return agc_plateau(frame, **kw)
    raise ValueError(f"AGC mode must be one of {AGC_MODES}, got {mode!r}")


@dataclass(frozen=True)
class DisplayScale:
    """One AGC mapping for a whole sequence, so that a hotter frame looks hotter: a monotone piecewise-linear map from
    the frames' values to display counts and back (a colour bar's ticks).

    Attributes
    ----------
    mode : str
        One of :data:`AGC_MODES`.
    values : ndarray
        Increasing break points [the frames' unit].
    levels : ndarray
        Their display counts, increasing from 0 to 255 [display counts].
    """

    mode: str
    values: np.ndarray
    levels: np.ndarray

    def apply(self, frame) -> np.ndarray:
        """A frame's 8-bit display (non-finite values at the bottom).

        Parameters
        ----------
        frame : ndarray
            [the frames' unit].

        Returns
        -------
        ndarray of uint8
        """
        x = np.asarray(frame, np.float64)
        x = np.where(np.isfinite(x), x, self.values[0])
        return np.rint(np.interp(x, self.values, self.levels)).astype(np.uint8)

    def value_at(self, level) -> np.ndarray:
        """The value shown at display count ``level`` (the inverse map; a colour bar's tick labels).

        Parameters
        ----------
        level : float or ndarray
            [display counts], in [0, 255].

        Returns
        -------
        ndarray
            [the frames' unit].
        """
        lv = np.asarray(self.levels, np.float64)
        # a flat stretch (empty bins) kept by its two ends: a count above it is found between its last value and the
        # next break point
        keep = np.ones(lv.size, bool)
        keep[1:-1] = (lv[1:-1] != lv[:-2]) | (lv[1:-1] != lv[2:])
        return np.interp(np.asarray(level, np.float64), lv[keep], np.asarray(self.values, np.float64)[keep])


def display_scale(cube, mode: str = "linear", tail_percent: float = 0.5, plateau: float | None = None,
                  n_bins: int = 4096) -> DisplayScale:
    """The AGC of :func:`agc_linear` (tail rejection) or :func:`agc_plateau` (plateau equalisation) computed over
    every frame of ``cube`` together: one scale for the sequence.

    Parameters
    ----------
    cube : ndarray
        The frames [DN or e-].
    mode : str
        ``linear`` or ``plateau``.
    tail_percent : float
        ``linear``: share of the sequence's values clipped at each end [%], in [0, 50).
    plateau : float, optional
        ``plateau``: the cap on a histogram bin's count [pixels] (default: 1 % of one frame's pixels).
    n_bins : int
        ``plateau``: histogram bins over the sequence's range [1].

    Returns
    -------
    DisplayScale
    """
    a = np.asarray(cube, np.float64)
    fin = a[np.isfinite(a)]
    if mode not in AGC_MODES:
        raise ValueError(f"AGC mode must be one of {AGC_MODES}, got {mode!r}")
    if not 0 <= tail_percent < 50:
        raise ValueError(f"AGC tail must be in [0, 50) %, got {tail_percent}")
    if fin.size == 0:
        return DisplayScale(mode, np.array([0.0, 1.0]), np.array([0.0, 255.0]))
    if mode == "linear":
        lo, hi = (float(v) for v in np.percentile(fin, [tail_percent, 100 - tail_percent]))
        return DisplayScale(mode, np.array([lo, hi if hi > lo else lo + 1.0]), np.array([0.0, 255.0]))
    lo, hi = float(fin.min()), float(fin.max())
    if hi <= lo:
        return DisplayScale(mode, np.array([lo, lo + 1.0]), np.array([0.0, 255.0]))
    counts, edges = np.histogram(fin, bins=int(n_bins), range=(lo, hi))
    per_frame = a[0].size if a.ndim >= 3 else a.size
    cap = plateau if plateau is not None else max(1.0, 0.01 * per_frame) * (fin.size / max(per_frame, 1))
    if not cap > 0:
        raise ValueError(f"AGC plateau must be > 0 pixels, got {plateau}")
    cdf = np.concatenate([[0.0], np.cumsum(np.minimum(counts, cap))])
    return DisplayScale(mode, edges, 255.0 * cdf / cdf[-1])
