"""A camera's defect map from a CSV file: columns ``row``, ``col`` (0-based FPA indices) and ``kind`` (``dead``: no
response, reads the black level; ``hot``: full scale whatever the scene; ``stuck``: one code whatever the scene, the
pixel's own from the fixed pattern's seed), a header row naming them, ``#`` comments
allowed -- the list a camera's characterisation or its maker's bad-pixel table gives. Read into
:attr:`~mitsuba_ir.config.readout.ReadoutSpec.defects`, validated there."""
from __future__ import annotations

from pathlib import Path

from mitsuba_ir.config.readout import DEFECT_KINDS

COLUMNS = ("row", "col", "kind")


def read_defect_map(path) -> tuple:
    """The listed defects of ``path``.

    Parameters
    ----------
    path : str or Path
        The CSV file.

    Returns
    -------
    tuple of (int, int, str)
        (row [px], column [px], kind).

    Raises
    ------
    ValueError
        A missing file or column, a row or column that is not an integer >= 0, an unknown kind (naming the file and
        the line).
    """
    from mitsuba_ir.io.files import read_csv_rows  # lazy: io.files loads NumPy, the command line's --help does not

    p = Path(path)
    out = []
    for i, row in enumerate(read_csv_rows(p, COLUMNS, "defect map"), start=2):
        try:
            r, c = int(row["row"]), int(row["col"])
        except (TypeError, ValueError):
            raise ValueError(f"defect map {p} line {i}: row and col must be integers") from None
        kind = str(row["kind"]).strip().lower()
        if r < 0 or c < 0 or kind not in DEFECT_KINDS:
            raise ValueError(f"defect map {p} line {i}: row, col >= 0 and kind {', '.join(DEFECT_KINDS)}, got "
                             f"{row['row']}, {row['col']}, {row['kind']}")
        out.append((r, c, kind))
    return tuple(out)
