"""A line-of-sight jitter PSD from a CSV file: columns ``frequency_hz`` and ``psd_rad2_per_hz`` (one-sided, per
axis; a header row naming them, ``#`` comments allowed), the form STK EOIR and platform data sheets give. Read into
a :class:`~mitsuba_ir.config.motion.Motion`'s PSD, validated there (increasing frequencies >= 0, values >= 0,
finite)."""
from __future__ import annotations

from pathlib import Path

COLUMNS = ("frequency_hz", "psd_rad2_per_hz")


def read_jitter_psd(path) -> tuple:
    """The PSD's nodes from ``path``.

    Parameters
    ----------
    path : str or Path
        The CSV file.

    Returns
    -------
    frequency_hz : tuple of float
        [Hz].
    psd_rad2_per_hz : tuple of float
        [rad^2 Hz-1].

    Raises
    ------
    ValueError
        A missing file or column, a value that is not a number (naming the file and the row).
    """
    from mitsuba_ir.io.files import read_csv_rows  # lazy: io.files loads NumPy, the command line's --help does not

    p = Path(path)
    f, s = [], []
    for i, row in enumerate(read_csv_rows(p, COLUMNS, "jitter PSD file"), start=2):
        try:
            f.append(float(row[COLUMNS[0]]))
            s.append(float(row[COLUMNS[1]]))
        except (TypeError, ValueError):
            raise ValueError(f"jitter PSD file {p} row {i}: not a number") from None
    return tuple(f), tuple(s)
