"""``mitsuba-ir study``: the thesis' SNR study with its ledger and report."""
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


@app.command()
@contract(plans.study)
def study(out: Path = typer.Option(Path("out/study"), "-o", "--output", help="output folder"),
          thesis: bool = typer.Option(False, "--thesis", help="all of the thesis' stated assumptions on "
                                      "(flat target, tau_atm 0.64/0.54, eq. 3.24 weights, pixel MTF, Table 4.1 cutoffs)"),
          spp: int | None = typer.Option(None, min=1, help="samples per pixel per pass (default 9, with the diffuse "
                                         "and specular layers in closed form where they hold)"),
          bins: int = typer.Option(16, min=1, help="wavelength bins per band"),
          quick: bool = typer.Option(False, help="smoke run: oversampling 2, 8 spp, 4 bins")) -> None:
    """The thesis' 264-configuration SNR study (Tables 4.3-4.15) with the factor ledger and report.html."""
    from mitsuba_ir.analysis.study import n_steps, run_study  # lazy: loads NumPy; --help does not
    from mitsuba_ir.report.study import write_study  # lazy: loads NumPy; --help does not

    film = None
    if quick:
        film, spp, bins = 512, spp or 8, 4
    if out.exists() and not out.is_dir():
        raise CliError(f"output {out} exists and is not a folder")

    from rich.progress import TimeRemainingColumn  # lazy: loaded when the command runs, not for --help

    with progress_bar() as prog:
        prog.columns = (*prog.columns, TimeRemainingColumn())
        task = prog.add_task("study", total=n_steps(bins))
        result = run_study(out / "cache", thesis=thesis, spp=spp, bins=bins, film_size=film,
                           progress=lambda n, d: prog.update(task, advance=n, description=f"study: {d}"))
        prog.update(task, completed=n_steps(bins))
    summary = write_study(out, result, quick=quick)
    t = Table(title=f"Ledger ({summary['mode']} mode): ours / thesis, geometric mean over each table")
    for col in ("table", "pixel", "detector", "tau [ms]", "default", "--thesis", "product of factors", "measured", "closure"):
        t.add_column(col, justify="right")
    for r in summary["ledger"]:
        t.add_row(r["table"], r["pixel"], r["detector"], f"{r['integration_time_s'] * 1e3:g}", f"{r['ratio']['default']:.3f}",
                  f"{r['ratio']['+table_cutoffs']:.3f}", f"{r['product_of_factors']:.3f}", f"{r['measured_factor']:.3f}",
                  f"{r['closure']:+.3f}")
    console.print(t)
    for band, pix in summary["pixels"].items():
        for name, (r, c, meaning) in pix.items():
            console.print(f"{band} {name}: FPA (row, col) ({r}, {c}), 0-based (the thesis' 1-based ({r + 1},{c + 1})) "
                          f"-- {meaning}")
    console.print(f"wrote {out / 'snr.csv'}, tables_*.md/csv, ledger.json/csv, figures and {out / 'report.html'} "
                  f"({summary['seconds']['total']:.1f} s)")
