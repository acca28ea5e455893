"""Small on-disk caches of computed arrays (``$MITSUBA_IR_CACHE/<name>`` or ``~/.cache/mitsuba-ir/<name>``): an
entry is one ``.npz`` named by a hash of everything it depends on, written atomically; an unreadable or non-finite
entry is named in a warning, removed and computed again; a read-only cache is bypassed with a warning.  Users: the
NUC tables (:mod:`mitsuba_ir.io.nuc_cache`) and the specular lobe tables (:mod:`mitsuba_ir.render.specular`)."""
from __future__ import annotations

import hashlib
import os
import warnings
from pathlib import Path

import numpy as np

from mitsuba_ir.io.files import atomic_output


def cache_dir(name: str) -> Path:
    """The cache ``name``'s folder.

    Parameters
    ----------
    name : str
        The cache (a folder name).

    Returns
    -------
    Path
    """
    base = os.environ.get("MITSUBA_IR_CACHE")
    return (Path(base) if base else Path.home() / ".cache" / "mitsuba-ir") / name


def cache_key(*parts) -> str:
    """A hash of the text of ``parts`` (their ``repr``): put a version number first.

    Parameters
    ----------
    *parts
        What the entry depends on.

    Returns
    -------
    str
    """
    return hashlib.sha256(repr(parts).encode()).hexdigest()[:32]


def load(name: str, key: str, fields, finite=()) -> dict | None:
    """The arrays ``fields`` of entry ``key``, or None: absent, or unreadable or non-finite in ``finite`` (named in a
    warning, removed).

    Parameters
    ----------
    name : str
        The cache.
    key : str
        :func:`cache_key`.
    fields : sequence of str
        The arrays to read.
    finite : sequence of str
        Those that must be finite.

    Returns
    -------
    dict or None
        The arrays [their units].
    """
    path = cache_dir(name) / f"{key}.npz"
    if not path.is_file():
        return None
    try:
        with np.load(path) as z:
            out = {k: np.array(z[k]) for k in fields}
        if not all(np.all(np.isfinite(out[k])) for k in finite):
            raise ValueError("non-finite values")
        return out
    except Exception as exc:  # a truncated or corrupt entry: named, removed, computed again
        warnings.warn(f"cache entry {path} is unreadable ({exc}); computing it again", stacklevel=3)
        path.unlink(missing_ok=True)
        return None


def store(name: str, key: str, arrays: dict) -> None:
    """Keep ``arrays`` as entry ``key`` (atomically; a read-only cache is bypassed with a warning).

    Parameters
    ----------
    name : str
        The cache.
    key : str
        :func:`cache_key`.
    arrays : dict of str to ndarray
        The arrays [their units].
    """
    path = cache_dir(name) / f"{key}.npz"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_output(path, ".npz") as tmp, open(tmp, "wb") as f:
            np.savez(f, **{k: np.asarray(v) for k, v in arrays.items()})
    except OSError as exc:
        warnings.warn(f"cache {path.parent} is not writable ({exc.strerror or exc}); not kept", stacklevel=3)
