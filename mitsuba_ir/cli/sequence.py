"""``mitsuba-ir sequence``: frames of a laser-heated target over time, through the camera."""
from __future__ import annotations

import shutil
from pathlib import Path

import typer

from mitsuba_ir.cli import plans
from mitsuba_ir.cli.app import CliError, app, console, contract, err_console, progress_bar


@app.command()
@contract(plans.sequence)
def sequence(spec: Path = typer.Argument(None, help="sequence spec (YAML: fields of mitsuba_ir.analysis.sequence."
                                         "SequenceSpec; default: its defaults, 100 frames over 5 s)"),
             out: Path = typer.Option(Path("out/sequence"), "-o", "--output", help="output folder"),
             fit_power: bool = typer.Option(False, "--fit-power", help="also fit the laser power to all frames "
                                            "jointly through the heating model (power_fit.json)"),
             systematics: float | None = typer.Option(None, help="with --fit-power: refit with each of the heating "
                                                      "model's conductivity, thickness, absorptivity and beam radius "
                                                      "off by -/+ this fraction (e.g. 0.2) and state the systematic "
                                                      "error it makes (power_fit.json: systematics)")) -> None:
    """The laser heats the skin (mitsuba-ir heat's model); every frame is the fixed-geometry forward map of one
    render per band through the camera, with independent seeded noise; some frames are also rendered in full and
    compared; the parametric and inverse retrievals run on every estimate_every-th frame. A spec's trajectory: (range,
    altitude over the dwell, or a CSV) moves the engagement: a render per band and geometry block at its path's
    LOWTRAN7 atmosphere (docs/moving.md). Writes sequence.nc (time x band window: signal, noisy frame, SNR; peak
    temperature; the retrievals; range, elevation, aspect per frame), summary.csv, checks.csv, estimates.csv,
    frames_<band>.gif, frames_<band>.mp4 and T_peak.png."""
    from rich.progress import TimeRemainingColumn  # lazy: loaded when the command runs, not for --help

    from mitsuba_ir.analysis import sequence as Q  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.report.sequence import write_all  # lazy: loads matplotlib only where it is used

    if systematics is not None and not 0.0 < systematics < 1.0:
        raise CliError(f"--systematics must be a fraction in (0, 1), got {systematics}")
    if systematics is not None and not fit_power:
        raise CliError("--systematics needs --fit-power (it states the joint estimate's systematic error)")
    try:
        sp = Q.load_spec(spec) if spec is not None else Q.SequenceSpec()
    except (ValueError, TypeError) as exc:
        raise CliError(str(exc).splitlines()[0]) from None
    n = Q.n_steps(sp)
    with progress_bar() as prog:
        prog.columns = (*prog.columns, TimeRemainingColumn())
        task = prog.add_task("sequence", total=n)
        try:
            res = Q.run_sequence(sp, out, progress=lambda a, d: prog.update(task, advance=a, description=d))
        except ValueError as exc:
            raise CliError(str(exc).splitlines()[0]) from None
    res.files = write_all(res, sp, out)
    if fit_power:
        _fit_power(res, sp, out, systematics)
    shutil.rmtree(out / "work", ignore_errors=True)
    _print_summary(res, sp)
    stale = _remove_stale(out, res.files)
    console.print("wrote " + ", ".join(str(f) for f in res.files)
                  + (f"; removed an earlier run's {', '.join(stale)}" if stale else ""))


def _fit_power(res, sp, out: Path, systematics: float | None) -> None:
    """--fit-power: the laser power from every frame through the heating model (power_fit.json, T_peak.png with the
    fit), and with --systematics the fit's systematic error against a model off by that fraction."""
    from mitsuba_ir.analysis import sequence as Q  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.io.files import write_json  # lazy: loads NumPy only where it is used
    from mitsuba_ir.report.sequence import figure  # lazy: loads matplotlib only where it is used

    with err_console.status("fitting the laser power to every frame"):
        fit = Q.fit_absorbed_power(res, sp)
    if systematics is not None:
        with err_console.status(f"refitting with the heating model's inputs off by +-{systematics:g}"):
            fit.systematics = Q.power_fit_systematics(res, sp, fit, systematics)
    res.files.append(write_json(out / "power_fit.json", fit.to_dict()))
    figure(out / "T_peak.png", res, fit)  # with the fit
    console.print(f"laser power from all frames: {fit.power_w:.1f} +- {fit.power_sigma_w:.1f} W "
                  f"(truth {fit.true_power_w:.0f} W, {fit.power_w / fit.true_power_w - 1:+.2%}; "
                  f"chi^2 per pixel {fit.chi2_per_pixel:.3f}, {fit.evaluations} evaluations)")
    if fit.systematics is not None:
        sy = fit.systematics
        console.print(f"with the heating model's inputs known to +-{100 * systematics:g} %: power +- "
                      f"{sy['power_total_sigma_w']:.0f} W (systematic {sy['power_systematic_w']:.0f} W), last peak "
                      f"systematic {sy['peak_systematic_k']:.1f} K; "
                      + ", ".join(f"{k} {v['power_w']:.0f} W" for k, v in sy["systematic"].items()))


def _remove_stale(out: Path, written) -> list:
    """The folder's result is this run's, as a set: a file of the sequence's own outputs that an earlier run wrote
    and this one did not (estimates.csv of a run with retrievals, power_fit.json of a --fit-power run, the GIF of a
    band no longer in the spec) is removed, so nothing in the folder contradicts sequence.nc."""
    done = {Path(f).resolve() for f in written}
    stale = []
    for name in plans.SEQUENCE_FILES:
        p = out / name
        if p.is_file() and p.resolve() not in done:
            p.unlink()
            stale.append(name)
    return stale


def _print_summary(res, sp) -> None:
    """The sequence's lines: the peak's rise and the stages' CPU seconds, the last estimated frame's retrievals, the
    full-render checks."""
    cpu = res.cpu_s
    renders = "one render per band" if res.blocks is None else \
        f"one render per band in each of {len(res.blocks)} geometry blocks"
    console.print(f"{sp.frames} frames x {len(sp.bands)} band(s): peak {res.peak_temperature_k[0]:.0f} -> "
                  f"{res.peak_temperature_k[-1]:.0f} K; CPU s: heating {cpu['heat']:.1f}, {renders} "
                  f"{cpu['render']:.1f}, all frames {cpu['frames']:.2f}, full-render checks {cpu['checks']:.1f}")
    if res.geometry is not None:
        g = res.geometry
        console.print(f"engagement: range {g.range_m[0]:.0f} -> {g.range_m[-1]:.0f} m, elevation "
                      f"{g.elevation_deg[0]:.2f} -> {g.elevation_deg[-1]:.2f} deg ({sp.atmosphere} atmosphere per block)")
    est = res.estimates
    if est and est.frames:
        i = est.frames[-1]
        parts = [f"{m} {est.method(m)['peak_temperature_k'][-1]:.1f} +- {est.method(m)['peak_sigma_k'][-1]:.1f} K"
                 for m in est.methods]
        console.print(f"per-frame retrievals, frame {i} ({res.times_s[i]:g} s): " + ", ".join(parts) +
                      f" (truth {res.peak_temperature_k[i]:.1f} K; estimates.csv has every estimated frame)")
        inv = est.inverse or {}
        if inv.get("resolution_deficit_k") and inv["resolution_deficit_k"][-1] > inv["peak_sigma_k"][-1]:
            texel = inv["texel_m"][-1] if isinstance(inv["texel_m"], list) else inv["texel_m"]  # per frame when moving
            console.print(f"note: the spot is narrower than the inverse method's {100 * texel:.1f}-cm texels: "
                          f"its hottest texel may read up to {inv['resolution_deficit_k'][-1]:.0f} K below the point "
                          "peak, beyond its 1-sigma (the parametric method resolves it; docs/heating.md)")
    for c in res.checks:
        console.print(f"check frame {c['frame']} ({c['time_s']:g} s) {c['band']}: hot pixel fast {c['hot_fast_e']:.4g} "
                      f"e- vs full {c['hot_full_e']:.4g} +- {c['hot_full_se_e']:.2g} e- ({c['hot_rel_diff']:+.2%})")
