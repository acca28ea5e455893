"""``mitsuba-ir sweep``: a parameter sweep on Dask."""
from __future__ import annotations

import dataclasses
import socket
from pathlib import Path
from urllib.parse import urlsplit

import typer

from mitsuba_ir.cli import plans
from mitsuba_ir.cli.app import (
    STATE,
    CliError,
    app,
    console,
    contract,
    err_console,
    log,
    progress_bar,
)
from mitsuba_ir.io.optional import require


@app.command()
@contract(plans.sweep)
def sweep(spec: Path = typer.Argument(..., help="sweep spec (YAML): grid of Scenario fields, bands, times, render"),
          out: Path = typer.Option(..., "-o", "--output", help="result Dataset: OUT.nc (netCDF) or OUT.zarr"),
          scheduler: str | None = typer.Option(None, help="address of a running Dask scheduler (tcp://host:8786)"),
          workers: int | None = typer.Option(None, min=1, help="LocalCluster worker processes (default: cores / 2)"),
          compare_fixed: bool = typer.Option(False, "--compare-fixed", help="also run the spec with the fixed "
                                             "atmosphere (the shipped tables) into OUT_fixed.nc and plot both: "
                                             "OUT_atmosphere_<dimension>.png")) -> None:
    """Parameter sweep on Dask: one task per scenario, results as an xarray Dataset; resumable (sweep_cache/ beside
    OUT, shared by the sweeps in that folder)."""
    # lazy: loads NumPy; --help does not
    from mitsuba_ir.analysis.sweep import SweepError, cache_dir, load_spec, run_sweep, tasks

    # lazy: loads NumPy; --help does not
    from mitsuba_ir.report.sweep import atmosphere_comparison_figures, summary_figures, write_dataset

    if out.suffix not in (".nc", ".zarr"):
        raise CliError(f"output must end in .nc or .zarr, got {out}")

    for mod in ("yaml", "dask.distributed", "xarray", "h5netcdf" if out.suffix == ".nc" else "zarr"):
        require(mod, "mitsuba-ir sweep")  # before any work: the analysis extra
    if scheduler and workers:
        raise CliError("give --scheduler or --workers, not both")
    try:
        sp = load_spec(spec)
    except SweepError as exc:
        raise CliError(str(exc)) from None
    if scheduler:
        _check_scheduler(scheduler)
    if compare_fixed and sp.atmosphere == "fixed":
        raise CliError("--compare-fixed compares with the engagement's atmosphere: the spec already says "
                       "atmosphere: fixed")
    from rich.progress import TimeRemainingColumn  # lazy: loaded when the command runs, not for --help

    with progress_bar() as prog:
        prog.columns = (*prog.columns, TimeRemainingColumn())
        task = prog.add_task("sweep", total=len(tasks(sp)))
        ds = run_sweep(sp, out, scheduler=scheduler, workers=workers,
                       progress=lambda d, n, t: prog.update(task, completed=d, description=f"sweep: {t}"),
                       dashboard=lambda link: None if STATE["quiet"] else err_console.print(f"Dask dashboard: {link}"))
    write_dataset(ds, out)
    figs = summary_figures(ds, out, spec.stem)
    if compare_fixed:

        fixed_out = out.with_name(f"{out.stem}_fixed{out.suffix}")
        with progress_bar() as prog:
            task = prog.add_task("sweep (fixed atmosphere)", total=len(tasks(sp)))
            dsf = run_sweep(dataclasses.replace(sp, atmosphere="fixed"), fixed_out, scheduler=scheduler, workers=workers,
                            progress=lambda d, n, t: prog.update(task, completed=d, description=f"fixed: {t}"))
        write_dataset(dsf, fixed_out)
        figs += atmosphere_comparison_figures(ds, dsf, out, spec.stem)
    n_err = int((ds["error"] != "").sum())
    console.print(f"wrote {out} ({len(tasks(sp))} tasks, {n_err} failed; cache {cache_dir(out)}/) and "
                  f"{', '.join(str(f) for f in figs)}")
    if n_err:
        for e in sorted(set(ds["error"].values.ravel()) - {""}):
            log.warning("task failed: %s", e)
    n_sat = int(ds["saturated"].sum())
    if n_sat:
        log.warning("%d of %d named-pixel results reach the full well (variable 'saturated' in %s)", n_sat,
                    ds["saturated"].size, out)


def _check_scheduler(address: str) -> None:
    """One line, before any work, if nothing listens at the Dask scheduler's address (``tcp://host:port``): Dask's
    own client gives up after its connect timeout with a 76-line traceback."""
    u = urlsplit(address if "://" in address else f"tcp://{address}")
    if u.scheme not in ("tcp", "tls") or not u.hostname or not u.port:
        raise CliError(f"--scheduler must be tcp://HOST:PORT, got {address!r}")
    try:
        with socket.create_connection((u.hostname, u.port), timeout=5):
            pass
    except OSError as exc:
        raise CliError(f"--scheduler {address}: no Dask scheduler answers there ({exc.strerror or exc})") from None
