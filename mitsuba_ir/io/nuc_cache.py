"""The NUC tables of the simulated cameras, kept as a camera keeps its calibration: computed once per camera
(readout, detector, optics, scenario, integration time, band, FPA, seed) and reused by later frames and runs, in
this process and on disk (:mod:`mitsuba_ir.io.array_cache` ``nuc``: ``$MITSUBA_IR_CACHE/nuc`` or
``~/.cache/mitsuba-ir/nuc``; an unreadable entry is named, removed and computed again; a read-only cache is
bypassed)."""
from __future__ import annotations

from pathlib import Path

from mitsuba_ir.io import array_cache

#: bump when the calibration's computation changes (old entries are then never read)
NUC_CACHE_VERSION = 2

#: the arrays of a stored calibration
FIELDS = ("t1_k", "t2_k", "level1_dn", "level2_dn", "bad")

#: the cache's folder name
NAME = "nuc"


def nuc_cache_dir() -> Path:
    """The on-disk cache's folder.

    Returns
    -------
    Path
    """
    return array_cache.cache_dir(NAME)


def nuc_key(*parts) -> str:
    """The cache key of a calibration: a hash of the text of everything it depends on.

    Parameters
    ----------
    *parts
        The calibration's inputs (their ``repr`` is hashed).

    Returns
    -------
    str
    """
    return array_cache.cache_key(NUC_CACHE_VERSION, *parts)


def load(key: str) -> dict | None:
    """A stored calibration's arrays (:data:`FIELDS`), or None: absent, or unreadable (named in a warning, removed).

    Parameters
    ----------
    key : str
        :func:`nuc_key`.

    Returns
    -------
    dict or None
        Temperatures [K], levels [DN], the bad-pixel mask.
    """
    return array_cache.load(NAME, key, FIELDS, finite=("t1_k", "t2_k", "level1_dn", "level2_dn"))


def store(key: str, arrays: dict) -> None:
    """Keep a calibration's arrays (atomically; a read-only cache is bypassed with a warning).

    Parameters
    ----------
    key : str
        :func:`nuc_key`.
    arrays : dict of str to ndarray
        :data:`FIELDS` [K, DN, bool].
    """
    array_cache.store(NAME, key, {k: arrays[k] for k in FIELDS})
