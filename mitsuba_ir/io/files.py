"""Writing files so that nothing half-written is ever left and concurrent writers cannot mix.

:func:`atomic_output` yields a unique temporary path in the target's own folder (same file system,
so the final ``os.replace`` is atomic); on success it is renamed over the target, on any error
(or Ctrl-C) it is removed.  Two writers to one target each write their own temporary and the last
rename wins: the target is always one complete file.
"""
from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from mitsuba_ir.io import interrupt as _interrupt
from mitsuba_ir.io.optional import require


def umask() -> int:
    """The process umask.  Read from /proc/self/status (Linux >= 4.7) where it can be: the portable way, setting
    and restoring it (os has no getter), briefly changes it for every thread of the process.

    Returns
    -------
    int
        The umask.
    """
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class OutputError(ValueError):
    """An output path that cannot be written (one line naming it)."""


@contextlib.contextmanager
def atomic_output(path, suffix: str | None = None):
    """Context manager: a temporary path next to ``path`` that replaces it on success.

    ``suffix`` (default: the target's) keeps writers that pick the format by extension happy.

    Parameters
    ----------
    path : path-like
        The target.
    suffix : str, optional
        The temporary's suffix.

    Yields
    ------
    Path
        The temporary path to write.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    held = _interrupt.block()  # a signal between the temporary's creation and the try below would leave it
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.",
                                   suffix=".part" + (suffix if suffix is not None else path.suffix), dir=path.parent)
    except BaseException:
        _interrupt.unblock(held)
        raise
    os.close(fd)
    tmp = Path(tmp)
    try:
        _interrupt.unblock(held)  # a signal held since the temporary's creation raises here: the finally removes it
        yield tmp
        # mkstemp creates 0600; a finished output gets what a plain open() would give it under the
        # umask (0644 under 022), so colleagues, web servers and Dask workers can read it
        _interrupt.check()  # a Ctrl-C that C++ code swallowed still leaves no output
        if tmp.is_file():
            os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def listing(folder: Path, prefix: str | None = None) -> set:
    """Every file and folder under ``folder`` (only the top-level names starting with ``prefix``, or with ``.prefix``:
    the temporaries of :func:`atomic_output`, when given).

    Parameters
    ----------
    folder : Path
        The folder.
    prefix : str, optional
        Only top-level names starting with it (or with ``.prefix``).

    Returns
    -------
    set of Path
    """
    folder = Path(folder)
    if not folder.is_dir():
        return set()
    tops = [p for p in folder.iterdir() if prefix is None or p.name.startswith((prefix, "." + prefix))]
    out = set(tops)
    for t in tops:
        if t.is_dir() and not t.is_symlink():
            out.update(t.rglob("*"))
    return out


@contextlib.contextmanager
def removed_on_interrupt(folder, prefix: str | None = None, keep=None):
    """On KeyboardInterrupt inside the block, remove what the block created under ``folder`` -- every file and
    folder that was not there before (only names starting with ``prefix`` when given), except those ``keep(path)``
    accepts -- and ``folder`` itself if the block made it; then re-raise.  Nothing that existed before is touched.
    So an interrupted multi-file command (demo, study, bench, retrieve, camera) leaves no outputs behind.

    Parameters
    ----------
    folder : path-like
        The folder watched.
    prefix : str, optional
        Only names starting with it.
    keep : callable, optional
        ``keep(path)`` -> True for what stays.

    Yields
    ------
    None
    """
    folder = Path(folder)
    existed = folder.exists()
    before = listing(folder, prefix)
    try:
        yield
    except KeyboardInterrupt:
        for p in sorted(listing(folder, prefix) - before, key=lambda q: len(q.parts), reverse=True):
            if keep is not None and keep(p):
                continue
            try:
                if p.is_dir() and not p.is_symlink():
                    p.rmdir()  # emptied by the deeper entries first; a kept file keeps its folder
                else:
                    p.unlink()
            except OSError:
                pass
        if not existed:
            try:
                folder.rmdir()
            except OSError:
                pass
        raise


def write_text(path, text: str) -> Path:
    """Atomically write ``text`` to ``path``.

    Parameters
    ----------
    path : path-like
        The file.
    text : str
        Its content.

    Returns
    -------
    Path
    """
    with atomic_output(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_csv(path, header, rows, float_format: str | None = None, non_finite: str = "error",
              line_end: str = "\n") -> Path:
    """The one CSV writer of the package: ``header`` and ``rows`` (sequences in the header's order, or mappings whose
    keys beyond the header are ignored) written atomically to ``path``. Floats as ``float_format`` (e.g. ``"{:.6g}"``;
    None: Python's shortest round-trip repr); a non-finite float is an error naming the file and the column
    (``non_finite="error"``) or an empty cell (``"blank"``): no NaN or inf in a file. ``line_end``: the row separator
    (``"\\r\\n"``, the csv module's own, for the tables that always had it).

    Parameters
    ----------
    path : path-like
        The file.
    header : sequence of str
        The columns.
    rows : iterable
        Sequences in the header's order, or mappings.
    float_format : str, optional
        e.g. ``"{:.6g}"``.
    non_finite : {"error", "blank"}
        What a NaN or inf float does.
    line_end : str
        The row terminator.

    Returns
    -------
    Path
    """
    if non_finite not in ("error", "blank"):
        raise ValueError(f"non_finite must be 'error' or 'blank', got {non_finite!r}")
    header = list(header)

    def cell(col, v):
        if isinstance(v, float):  # (numpy's float64 too; a float32 is written as it prints)
            if not math.isfinite(v):
                if non_finite == "error":
                    raise ValueError(f"{path}: column {col} holds a non-finite value ({v})")
                return ""
            return float_format.format(v) if float_format else v
        return v

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator=line_end)
    w.writerow(header)
    for r in rows:
        vals = [r.get(c, "") for c in header] if isinstance(r, dict) else list(r)
        w.writerow([cell(c, v) for c, v in zip(header, vals)])
    return write_text(path, buf.getvalue())


def probe_writable(folder: Path) -> str | None:
    """None if a file can be created (and removed) in the existing ``folder``, else why not (the OS's words).

    Parameters
    ----------
    folder : Path
        An existing folder.

    Returns
    -------
    str or None
        None, or why not.
    """
    held = _interrupt.block()  # created and removed in one step: a Ctrl-C between them would leave the probe behind
    try:
        try:
            fd, tmp = tempfile.mkstemp(prefix=".mitsuba-ir-probe-", dir=folder)
        except OSError as exc:
            return exc.strerror or type(exc).__name__
        os.close(fd)
        try:
            os.unlink(tmp)
        except OSError:
            pass
        return None
    finally:
        _interrupt.unblock(held)  # a signal held meanwhile raises now, the probe removed


def nearest_existing(path: Path) -> Path:
    """``path`` or the nearest of its parents that exists (``.`` for a relative path with none).

    Parameters
    ----------
    path : Path
        A path.

    Returns
    -------
    Path
    """
    base = Path(path)
    while not base.exists() and base != base.parent:
        base = base.parent
    return base if str(base) else Path(".")


def check_folder_writable(folder: Path, what: str) -> None:
    """:class:`OutputError` unless ``folder`` exists as a folder and a file can be created in it, or it can be made
    (its nearest existing parent is a folder in which a file can be created).

    Parameters
    ----------
    folder : Path
        The folder.
    what : str
        Its role, for the message.
    """
    folder = Path(folder) if str(folder) else Path(".")
    label = what if what.endswith("folder") else f"{what} folder"
    base = nearest_existing(folder)
    if not base.is_dir():
        raise OutputError(f"{label} {folder} cannot be made: {base} is a file, not a folder")
    why = probe_writable(base)
    if why is not None:
        raise OutputError(f"{label} {base} is not writable (creating a file there: {why})")


def check_writable(path, what: str = "output") -> Path:
    """Raise :class:`OutputError` (one line) unless ``path`` can be created or replaced: the path is not a folder, and
    its folder exists and a file can be created in it, or it can be made (every command creates its output folder,
    when it writes: :func:`atomic_output` makes the missing folders, so a command that fails before writing leaves
    none).  Tried by creating and removing a temporary file in the nearest existing folder: ``os.access`` says yes to
    root everywhere, /proc included.  Call before expensive work (the CLI's commands do it through their
    :class:`~mitsuba_ir.io.outputs.OutputPlan`).

    Parameters
    ----------
    path : path-like
        The output.
    what : str
        Its role, for the message.

    Returns
    -------
    Path
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{what} {path} is a folder, not a file")
    check_folder_writable(path.parent if str(path.parent) else Path("."), what)
    return path


def refuse_overlap(outputs, inputs) -> None:
    """Raise :class:`OutputError` if any output path is one of the inputs (same file).

    Parameters
    ----------
    outputs, inputs : iterable of path-like
        The paths.
    """
    ins = {Path(p).resolve() for p in inputs}
    for o in outputs:
        if Path(o).resolve() in ins:
            raise OutputError(f"output {o} is also an input; choose another output name")


def require_finite(name: str, array) -> None:
    """Raise :class:`OutputError` naming ``name`` if ``array`` holds NaN or inf (no output file may).

    Parameters
    ----------
    name : str
        What the values are, for the message.
    array : float or ndarray
        The values [any unit].
    """
    a = np.asarray(array)
    if a.dtype.kind in "fc":
        bad = ~np.isfinite(a)
        n = int(bad.sum())
        if n:
            raise OutputError(f"refusing to write {name}: {n} non-finite value(s) (NaN or inf)")


def openexr():
    """The OpenEXR module with its compression threads on (one per core, at most 8): the spectral EXR's 65 ZIP
    channels then write in 0.65 s of wall time instead of 1.1 s (the same CPU seconds, the same bytes).

    Returns
    -------
    module
        ``OpenEXR``.
    """
    import OpenEXR  # lazy: OpenEXR loads only where it is used

    if OpenEXR.global_thread_count() == 0:
        OpenEXR.set_global_thread_count(min(os.cpu_count() or 1, 8))
    return OpenEXR


def write_netcdf(ds, path, what: str):
    """Write the xarray Dataset ``ds`` to ``path`` as netCDF (h5netcdf) atomically, after checking that every data
    variable is finite (:func:`require_finite`); ``what`` names the result in the missing-package message.

    Parameters
    ----------
    ds : xarray.Dataset
        The dataset.
    path : path-like
        The file.
    what : str
        The result's name, for the message.

    Returns
    -------
    Path
    """
    require("h5netcdf", what)
    for name, var in ds.data_vars.items():
        require_finite(name, var.values)
    path = Path(path)
    with atomic_output(path, ".nc") as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")
    return path


def read_csv_rows(path, columns: tuple, what: str) -> list:
    """The rows of a small CSV input file (a header row naming at least ``columns``; blank lines and ``#`` comments
    skipped), as dicts; ValueError naming ``what`` and the file when it is missing or lacks a column (a binary file's
    garbage names no column).

    Parameters
    ----------
    path : path-like
        The CSV file.
    columns : tuple of str
        The columns it must have.
    what : str
        Its role, for the messages.

    Returns
    -------
    list of dict
        The data rows, in order (the first is the file's row 2 of the kept lines).
    """
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"{what} {p} does not exist")
    with p.open(newline="", errors="replace") as fh:
        rows = csv.DictReader(line for line in fh if line.strip() and not line.lstrip().startswith("#"))
        if rows.fieldnames is None or any(c not in rows.fieldnames for c in columns):
            raise ValueError(f"{what} {p} needs the columns {', '.join(columns)}, got "
                             f"{', '.join(rows.fieldnames or []) or 'none'}")
        return list(rows)


def read_yaml(path, what: str, error=ValueError):
    """The parsed content of the YAML file ``path`` (a spec: ``what`` names it in the one-line errors), raising
    ``error`` when the file is missing or not valid YAML.

    Parameters
    ----------
    path : path-like
        The YAML file.
    what : str
        Its role, for the messages.
    error : type
        The exception raised.

    Returns
    -------
    object
        The parsed content.
    """
    yaml = require("yaml", f"a {what} in YAML")
    p = Path(path)
    if not p.is_file():
        raise error(f"{what} {p} does not exist")
    try:
        return yaml.safe_load(p.read_text())
    except UnicodeDecodeError:
        raise error(f"{what} {p}: not a text file (UTF-8), so not YAML") from None
    except yaml.YAMLError as exc:
        raise error(f"{what} {p}: not valid YAML ({str(exc).splitlines()[0]})") from None


def non_finite_keys(obj, where: str = "") -> list[str]:
    """The key paths (``a.b[2]``) of every NaN or inf float in a JSON-like ``obj`` (dicts, lists, tuples, numbers,
    NumPy scalars and arrays).

    Parameters
    ----------
    obj : object
        JSON-like.
    where : str
        The key path so far.

    Returns
    -------
    list of str
    """
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += non_finite_keys(v, f"{where}.{k}" if where else str(k))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            out += non_finite_keys(v, f"{where}[{i}]")
    elif isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fc" and not np.all(np.isfinite(obj)):
            out.append(where or "(value)")
    elif isinstance(obj, (float, np.floating)) and not math.isfinite(float(obj)):
        out.append(where or "(value)")
    return out


def write_json(path, obj, indent: int = 1, default=None) -> Path:
    """Atomically write ``obj`` as JSON to ``path``, refusing (:class:`OutputError`, naming the keys) any NaN or inf:
    Python's ``json`` would write ``NaN``, which is not JSON.  A value that may be undefined must be None (null).

    Parameters
    ----------
    path : path-like
        The file.
    obj : object
        JSON-like.
    indent : int
        Indentation.
    default : callable, optional
        ``json.dumps``' default.

    Returns
    -------
    Path
    """
    bad = non_finite_keys(obj)
    if bad:
        raise OutputError(f"refusing to write {path}: non-finite value(s) (NaN or inf) at {', '.join(bad[:5])}"
                          + (f" and {len(bad) - 5} more" if len(bad) > 5 else ""))
    return write_text(path, json.dumps(obj, indent=indent, default=default, allow_nan=False) + "\n")
