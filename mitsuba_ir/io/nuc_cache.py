"""The NUC tables of the simulated cameras, kept as a camera keeps its calibration: computed once per camera
(readout, detector, optics, scenario, integration time, band, FPA, seed) and reused by later frames and runs, in
this process and on disk (``$MITSUBA_IR_CACHE/nuc`` or ``~/.cache/mitsuba-ir/nuc``; an unreadable entry is named,
removed and computed again; a read-only cache is bypassed)."""
from __future__ import annotations

import hashlib
import os
import warnings
from pathlib import Path

import numpy as np

from mitsuba_ir.io.files import atomic_output

#: bump when the calibration's computation changes (old entries are then never read)
NUC_CACHE_VERSION = 2

#: the arrays of a stored calibration
FIELDS = ("t1_k", "t2_k", "level1_dn", "level2_dn", "bad")


def nuc_cache_dir() -> Path:
    """The on-disk cache's folder.

    Returns
    -------
    Path
    """
    base = os.environ.get("MITSUBA_IR_CACHE")
    return (Path(base) if base else Path.home() / ".cache" / "mitsuba-ir") / "nuc"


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
    text = repr((NUC_CACHE_VERSION, *parts))
    return hashlib.sha256(text.encode()).hexdigest()[:32]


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
    path = nuc_cache_dir() / f"{key}.npz"
    if not path.is_file():
        return None
    try:
        with np.load(path) as z:
            out = {k: np.array(z[k]) for k in FIELDS}
        if not all(np.all(np.isfinite(out[k])) for k in ("t1_k", "t2_k", "level1_dn", "level2_dn")):
            raise ValueError("non-finite values")
        return out
    except Exception as exc:  # a truncated or corrupt entry: named, removed, computed again
        warnings.warn(f"NUC cache entry {path} is unreadable ({exc}); computing it again", stacklevel=2)
        path.unlink(missing_ok=True)
        return None


def store(key: str, arrays: dict) -> None:
    """Keep a calibration's arrays (atomically; a read-only cache is bypassed with a warning).

    Parameters
    ----------
    key : str
        :func:`nuc_key`.
    arrays : dict of str to ndarray
        :data:`FIELDS` [K, DN, bool].
    """
    path = nuc_cache_dir() / f"{key}.npz"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_output(path, ".npz") as tmp, open(tmp, "wb") as f:
            np.savez(f, **{k: np.asarray(arrays[k]) for k in FIELDS})
    except OSError as exc:
        warnings.warn(f"NUC cache {path.parent} is not writable ({exc.strerror or exc}); not kept", stacklevel=2)
