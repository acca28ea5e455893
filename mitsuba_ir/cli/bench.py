"""``mitsuba-ir bench``: accuracy against CPU time, the renderer against the thesis' method."""
from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from mitsuba_ir.cli import plans
from mitsuba_ir.cli.app import (
    CliError,
    app,
    console,
    contract,
    progress_bar,
)
from mitsuba_ir.cli.choices import Band, value


@app.command()
@contract(plans.bench)
def bench(out_dir: Path = typer.Option(Path("bench"), "-o", "--output", help="folder for bench.csv, bench.png, bench.json"),
          quick: bool = typer.Option(False, "--quick", help="a small film, 4 bins, MWIR only (seconds; for the tests)"),
          band: list[Band] | None = typer.Option(None, "--band", case_sensitive=False, help="a band (repeatable; default both)"),
          whole_process: bool = typer.Option(True, help="also time the commands as whole processes (render + "
                                             "camera, simulate) beside the thesis' method as a process")) -> None:
    """Accuracy against time in one run: the render + camera route over spp, bins, oversampling, the render's pass
    options and the camera path, against the thesis' method in NumPy; error vs a closed-form reference at the hot
    spot, body and background pixels; then the commands as whole processes (what a user pays: start-up, imports,
    files) beside the thesis' method run as a process. Writes CSVs, a Pareto plot (defaults marked) and the run's
    machine facts."""
    # lazy: loads NumPy; --help does not
    from mitsuba_ir.analysis.bench import CLASSES, grid, process_table, run_bench, table
    from mitsuba_ir.io.files import check_writable  # lazy: loads NumPy; --help does not
    from mitsuba_ir.report.bench import write_outputs  # lazy: loads NumPy; --help does not

    band = [value(b) for b in band] if band else None
    if out_dir.exists() and not out_dir.is_dir():
        raise CliError(f"--output {out_dir} exists and is not a folder")
    out_dir.mkdir(parents=True, exist_ok=True)
    for name in ("bench.csv", "bench.png", "bench.json", "bench_processes.csv"):
        check_writable(out_dir / name)
    n_bands = len(band) if band else (1 if quick else 2)
    with progress_bar() as prog:
        task = prog.add_task("bench", total=n_bands * (3 + len(grid(quick)) + int(whole_process)))
        state = {"first": True}

        def tick(desc):
            prog.update(task, advance=0 if state["first"] else 1, description=f"bench: {desc}")
            state["first"] = False

        rows, meta = run_bench(quick=quick, bands=band or None, progress=tick, whole_process=whole_process)
    t = Table(title=f"accuracy vs CPU time ({meta['machine']})")
    for col in ("band", "configuration", "render CPU [s]", "camera CPU [s]", "x baseline",
                *(f"error {c}" for c in CLASSES)):
        t.add_column(col)
    for r in table(rows):
        t.add_row(*r)
    console.print(t)
    if meta.get("processes"):
        t = Table(title="whole processes: CPU seconds (user + system), best of 2, warm kernel cache")
        for col in ("band", "route", "CPU [s]", "x thesis method (process)", "x independent script"):
            t.add_column(col)
        for r in process_table(meta):
            t.add_row(*r)
        console.print(t)
    paths = write_outputs(rows, {**meta, "command": "mitsuba-ir bench" + (" --quick" if quick else "")}, out_dir)
    console.print("wrote " + ", ".join(str(p) for p in paths))
