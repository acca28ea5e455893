"""``mitsuba-ir scenes``: list or copy the shipped scenes."""
from __future__ import annotations

import shutil
from pathlib import Path

import typer
from rich.table import Table

from mitsuba_ir.cli import plans
from mitsuba_ir.cli.app import (
    CliError,
    app,
    console,
    contract,
)
from mitsuba_ir.scene.info import read_defaults
from mitsuba_ir.scene.shipped import HERE, names


@app.command()
@contract(plans.copy_to)
def scenes(copy_to: Path | None = typer.Option(None, "--copy-to", help="copy the shipped scenes and their data "
                                                  "into this folder (created; existing files are not replaced)")) -> None:
    """List the shipped scenes (names for `mitsuba-ir render NAME`) and where they are; optionally copy them out."""

    t = Table(title=f"shipped scenes ({HERE})")
    for col in ("name", "band", "band [nm]", "file"):
        t.add_column(col)
    for n in names():
        d = read_defaults(HERE / f"{n}.xml")
        t.add_row(n, d.get("band", ""), f"{d.get('band_lo_nm', '')}-{d.get('band_hi_nm', '')}", str(HERE / f"{n}.xml"))
    console.print(t)
    if copy_to is not None:
        if copy_to.exists() and not copy_to.is_dir():
            raise CliError(f"--copy-to {copy_to} exists and is not a folder")
        copied, kept = [], []
        for src in [*(HERE / f"{n}.xml" for n in names()), *sorted((HERE / "data").iterdir())]:
            dst = copy_to / src.relative_to(HERE)
            if dst.exists():
                kept.append(dst)
                continue
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)
            copied.append(dst)
        console.print(f"copied {len(copied)} file(s) to {copy_to}" + (f"; kept {len(kept)} existing" if kept else ""))
