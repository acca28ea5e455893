"""``mitsuba-ir examples``: list or copy the shipped examples (the Python chain, a user mesh, a sweep spec)."""
from __future__ import annotations

import json
import shutil
from importlib import resources
from pathlib import Path

import typer
from rich.table import Table

from mitsuba_ir.cli import plans
from mitsuba_ir.cli.app import CliError, app, console, contract


def examples_dir() -> Path:
    """The shipped examples (package data of the wheel: ``mitsuba_ir/examples``)."""
    return Path(str(resources.files("mitsuba_ir") / "examples"))


def _first_line(p: Path) -> str:
    text = p.read_text()
    if p.suffix == ".py":
        return text.split('"""', 2)[1].strip().splitlines()[0] if text.startswith('"""') else ""
    if p.suffix == ".ipynb":  # the first markdown cell's title

        cells = [c for c in json.loads(text)["cells"] if c["cell_type"] == "markdown"]
        return "".join(cells[0]["source"]).splitlines()[0].lstrip("# ").strip() if cells else ""
    return next((ln.lstrip("# ").strip() for ln in text.splitlines() if ln.startswith("#")), "")


@app.command()
@contract(plans.copy_to)
def examples(copy_to: Path | None = typer.Option(None, "--copy-to", help="copy the examples into this folder "
                                                  "(created; existing files are not replaced)")) -> None:
    """List the shipped examples and how to run them; optionally copy them out."""
    here = examples_dir()
    files = sorted(p for p in here.iterdir() if p.suffix in (".py", ".yaml", ".ipynb"))
    t = Table(title=f"examples ({here})")
    for col in ("file", "what", "run"):
        t.add_column(col)
    for p in files:
        run = {".py": f"python {p.name} [OUT_DIR]", ".ipynb": f"jupyter lab {p.name}"}.get(
            p.suffix, f"mitsuba-ir sweep {p.name} -o out/{p.stem}.nc")
        t.add_row(p.name, _first_line(p), run)
    console.print(t)
    if copy_to is not None:
        if copy_to.exists() and not copy_to.is_dir():
            raise CliError(f"--copy-to {copy_to} exists and is not a folder")
        copy_to.mkdir(parents=True, exist_ok=True)
        copied = [shutil.copy2(p, copy_to / p.name) for p in files if not (copy_to / p.name).exists()]
        kept = len(files) - len(copied)
        console.print(f"copied {len(copied)} file(s) to {copy_to}" + (f"; kept {kept} existing" if kept else ""))
