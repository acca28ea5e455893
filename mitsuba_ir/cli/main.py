"""Command-line interface, ``mitsuba-ir COMMAND``: ``demo``, ``render``, ``camera``, ``study``, ``retrieve``,
``scenes``, ``sweep``, ``bench`` (``mitsuba-ir --help`` lists them with their options).

Parsing and printing only: the work is done by the layers below (docs/architecture.md).  Bad input is reported in
one line naming what is wrong, with exit status 2; Ctrl-C exits 130 and leaves nothing half-written.
"""
from __future__ import annotations

import contextlib
import logging
import math
import sys
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from mitsuba_ir.config.scenario import BAND_DETECTOR

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="mitsuba-ir: spectral infrared camera simulator on Mitsuba 3.")
console = Console(width=None if Console().is_terminal else 120)
err_console = Console(stderr=True, width=None if Console(stderr=True).is_terminal else 120)


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import version

        typer.echo(f"mitsuba-ir {version('mitsuba-ir')}")
        raise typer.Exit()


#: set by the global options (see _root)
_STATE = {"quiet": False}
log = logging.getLogger("mitsuba_ir")
LOG_LEVELS = ("debug", "info", "warning", "error")


class _PlainFormatter(logging.Formatter):
    """``mitsuba-ir: warning: message`` -- one greppable line per record (stderr that is not a terminal)."""

    def format(self, record):
        return f"mitsuba-ir: {record.levelname.lower()}: {record.getMessage()}"


def setup_logging(level: str = "warning") -> None:
    """Log records of ``mitsuba_ir`` go to stderr: through rich's handler on a terminal, as one plain
    ``mitsuba-ir: <level>: ...`` line otherwise."""
    if level not in LOG_LEVELS:
        raise CliError(f"--log-level must be one of {', '.join(LOG_LEVELS)}, got {level!r}")
    if err_console.is_terminal:
        from rich.logging import RichHandler

        handler = RichHandler(console=err_console, show_time=False, show_path=False, markup=False)
    else:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(_PlainFormatter())
    log.handlers[:] = [handler]
    log.setLevel(level.upper())
    log.propagate = False


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="print the version and exit"),
          quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bars or status lines; "
                                     "warnings and errors still go to stderr, results to stdout"),
          verbose: bool = typer.Option(False, "--verbose", "-v", help="log each stage (= --log-level info)"),
          log_level: str = typer.Option("warning", help="debug, info, warning or error (stderr)"),
          threads: int | None = typer.Option(None, help="Dr.Jit/Mitsuba worker threads (default: all cores)")) -> None:
    """mitsuba-ir: spectral infrared camera simulator on Mitsuba 3.

    Results (tables, "wrote ...") go to stdout; progress, log records, warnings and errors to stderr."""
    if quiet and verbose:
        raise CliError("give --quiet or --verbose, not both")
    _STATE["quiet"] = quiet
    setup_logging("info" if verbose and log_level == "warning" else log_level.lower())
    if threads is not None:
        if threads < 1:
            raise CliError(f"--threads must be >= 1, got {threads}")
        from mitsuba_ir.kernel.runtime import set_threads

        set_threads(threads)
        log.info("Dr.Jit threads: %d", threads)


def _cleans_up(target):
    """Command decorator: if the command is interrupted (Ctrl-C), the files and folders it created are removed
    (:func:`mitsuba_ir.io.files.removed_on_interrupt`); ``target(kwargs)`` gives (folder, name prefix or None, keep)."""
    import functools

    def deco(fn):
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            from mitsuba_ir.io.files import removed_on_interrupt

            folder, prefix, keep = target(kwargs)
            with removed_on_interrupt(folder, prefix, keep):
                return fn(*args, **kwargs)
        return wrapper
    return deco


def _sweep_cleanup(kw):
    out = Path(kw["out"])
    cache = out.name + ".cache"
    # finished tasks' cache files stay (the sweep resumes from them); an interrupted task's .work folder goes
    return out.parent, out.name, lambda p: p.parent.name == cache and p.suffix == ".json"


def radiometry_summary(scenario=None) -> list[dict]:
    """In-band blackbody radiances of the default scenario's peak and body
    temperatures in both bands, W/(m^2 sr) and photons/(s m^2 sr)."""
    from mitsuba_ir.config.scenario import DEFAULT
    from mitsuba_ir.physics.radiometry import band_radiance

    sc = scenario or DEFAULT
    rows = []
    for band in sc.bands.values():
        for label, t in (("peak", sc.peak_temperature_k), ("body", sc.body_temperature_k)):
            rows.append(dict(band=band.name, lo_m=band.lo_m, hi_m=band.hi_m, detector=band.detector,
                             what=label, temperature_k=t,
                             radiance_w=band_radiance(t, band.lo_m, band.hi_m),
                             radiance_q=band_radiance(t, band.lo_m, band.hi_m, photon=True)))
    return rows


@app.command()
@_cleans_up(lambda kw: (kw["out_dir"], None, None))
def demo(out_dir: Path = typer.Option(Path("out"), help="where the demo writes its files"),
         spp: int | None = typer.Option(None, help="samples per pixel (default: the scenes')"),
         bins: int = typer.Option(16, help="wavelength bins per band"),
         quick: bool = typer.Option(False, help="smoke run: oversampling 2, 4 spp, 4 bins"),
         overwrite: bool = typer.Option(False, help="replace the files of an earlier demo in OUT_DIR")) -> None:
    # size: the demo is a script: scenario table, band radiances, two renders, the camera for each band and time
    """Run the main job on the default scenario (Table 4.1): render both bands, then the camera.

    Without --overwrite an OUT_DIR that already holds files gets a fresh run folder inside it
    (OUT_DIR/run-YYYYmmdd-HHMMSS), so no earlier result is replaced."""
    import time as _time

    from mitsuba_ir.config.scenario import DEFAULT as sc

    if out_dir.exists() and not out_dir.is_dir():
        raise CliError(f"--out-dir {out_dir} exists and is not a folder")
    if not overwrite and out_dir.is_dir() and any(out_dir.iterdir()):
        out_dir = out_dir / _time.strftime("run-%Y%m%d-%H%M%S")

    scen_rows = []
    t = Table(title="Default scenario (thesis Table 4.1, SI units)")
    t.add_column("parameter")
    t.add_column("value", justify="right")
    t.add_column("thesis")
    for name, val, ref in [
        ("slant range [m]", f"{sc.slant_range_m:.1f}", "15794 (s_trg)"),
        ("elevation [deg]", f"{sc.elevation_deg:.2f}", "61.6"),
        ("aperture / obscuration [m]", f"{sc.aperture_m} / {sc.obscuration_m}", "0.6 / 0.2"),
        ("focal length [m], F/#", f"{sc.focal_length_m}, {sc.f_number:.1f}", "6, 10"),
        ("A_eff [m^2] (eq. 3.14)", f"{sc.effective_aperture_m2:.5f}", "pi/4 (D^2 - D_obsc^2)"),
        ("pixel pitch [m], FPA", f"{sc.pixel_pitch_m:g}, {sc.fpa_pixels}x{sc.fpa_pixels}", "25e-6, 256"),
        ("IFOV [rad] / footprint [m]", f"{sc.ifov_rad:.3e} / {sc.pixel_footprint_m:.4f}", ""),
        ("peak / body temperature [K]", f"{sc.peak_temperature_k:g} / {sc.body_temperature_k:g}", "800 / 300"),
        ("hot-spot sigma [m], radius [m]", f"{sc.hotspot_sigma_m}, {sc.target_radius_m}", "0.2, 0.5"),
        ("rho_spec / rho_diff", f"{sc.rho_spec} / {sc.rho_diff}", "0-1 (study)"),
        ("integration times [s]", ", ".join(f"{x:g}" for x in sc.integration_times_s), "0.125e-3, 1e-3"),
    ]:
        t.add_row(escape(name), val, escape(ref))
        scen_rows.append({"parameter": name, "value": val, "thesis": ref})
    console.print(t)

    r = Table(title="In-band blackbody radiance (eq. 2.14)")
    for col in ("band", "detector", "T [K]", "L [W/(m^2 sr)]", "L_q [photons/(s m^2 sr)]"):
        r.add_column(escape(col), justify="right")
    for row in radiometry_summary(sc):
        r.add_row(f"{row['band']} {row['lo_m']*1e6:g}-{row['hi_m']*1e6:g} um", row["detector"],
                  f"{row['temperature_k']:g} ({row['what']})", f"{row['radiance_w']:.6g}", f"{row['radiance_q']:.6g}")
    console.print(r)

    from mitsuba_ir.scene.shipped import path as scene_path

    out_dir.mkdir(parents=True, exist_ok=True)
    console.print(f"demo output folder: {out_dir}")
    save_table(scen_rows, out_dir / "scenario")
    save_table(radiometry_summary(sc), out_dir / "band_radiance")
    results = {}
    defines = {"film_size": str(2 * sc.fpa_pixels)} if quick else {}
    if quick:
        spp, bins = spp or 4, 4
    for band in ("mwir", "lwir"):
        results[band] = run_render(scene_path(f"detec_{band}.xml"), out_dir / f"detec_{band}.exr", defines, None, spp,
                                   bins, label=f"render {band.upper()}", closed_form_diffuse=True)
    render_rows = []
    s = Table(title="Rendered at-aperture radiance (band-integrated, W/(m^2 sr))")
    for col in ("band", "hot-spot pixel", "body pixel", "background", "passes", "time [s]"):
        s.add_column(escape(col), justify="right")
    from mitsuba_ir.camera.pixels import film_pixel, named_pixels

    for band, res in results.items():
        img = res.image
        dl = (res.info.hi_m - res.info.lo_m) * 1e9 / len(img.wavelength_m)  # nm per bin
        tot = img.radiance.sum(0) * dl
        # the camera's named pixels (one rule), read at the render pixel in the middle of each
        at = {k: float(tot[film_pixel(p, img)]) for k, p in named_pixels(img).items()}
        s.add_row(band, f"{at['hot spot']:.4g}", f"{at['body']:.4g}", f"{at['background']:.4g}",
                  "+".join(p[:4] for p in res.passes), f"{res.seconds['total']:.1f}")
        render_rows.append({"band": band, "hotspot_W_m-2_sr-1": at["hot spot"], "body_W_m-2_sr-1": at["body"],
                            "background_W_m-2_sr-1": at["background"], "passes": "+".join(res.passes),
                            "seconds": float(res.seconds["total"])})
    console.print(s)
    save_table(render_rows, out_dir / "render_summary")
    for res in results.values():
        console.print(f"wrote {res.path}")

    # camera stage: SNR maps of both bands (thesis figures 4.6/4.7) and the three-pixel summary
    from mitsuba_ir.camera.output import preview_png

    snr_maps = {}
    for band, det in BAND_DETECTOR.items():
        for tau in sc.integration_times_s:
            cam_out = out_dir / f"camera_{band}_{det}_{tau * 1e3:g}ms.exr"
            cres, pix = run_camera_cli(results[band].path, det, tau, cam_out)
            print_pixels(cres, pix, f"{band.upper()} / {det}, tau = {tau:g} s  (Table 4.15-style)",
                         save=pixels_base(cam_out))
            r0, c0 = pix["hot spot"]
            win = cres.snr[max(r0 - 32, 0):r0 + 32, max(c0 - 32, 0):c0 + 32]  # 64 x 64 FPA pixels round the target
            snr_maps[f"{band.upper()} {det}, {tau * 1e3:g} ms"] = win
    fig = preview_png(snr_maps, out_dir / "snr_maps.png",
                      "SNR per FPA pixel, 64 x 64 pixels round the hot spot (cf. thesis figures 4.6/4.7)")
    console.print(f"SNR maps: {fig}")
    console.print(f"spectral EXRs in {out_dir.resolve()}")

class CliError(Exception):
    """Bad input: printed as one line, exit status 2."""


def _parse_defines(defines) -> dict:
    out = {}
    for d in defines or []:
        if "=" not in d or not d.split("=", 1)[0].strip():
            raise CliError(f"-D expects name=value, got {d!r}")
        k, v = d.split("=", 1)
        k, v = k.strip(), v.strip()
        try:
            x = float(v)
        except ValueError:
            x = None
        if x is not None and not math.isfinite(x):
            raise CliError(f"-D {k}={v}: must be a finite number")
        out[k] = v
    return out


def _progress():
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    # progress on stderr, results (tables, "wrote ...") on stdout: `mitsuba-ir camera ... > table.txt` stays clean;
    # transient, so an error after the bar started is still the only line on stderr
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    console=err_console, transient=True, disable=_STATE["quiet"])


def _check_defines(scene: Path, defines: dict) -> None:
    """-D names must be defaults the scene's objects use (checked before anything starts): one line listing them
    (:func:`mitsuba_ir.scene.builder.check_overrides`)."""
    from mitsuba_ir.scene.builder import check_overrides

    check_overrides(scene, defines)


def run_render(scene: Path, out: Path, defines: dict, variant=None, spp=None, bins=16, mesh=None, label=None,
               allocate: bool = False, closed_form_diffuse: bool = False):
    # size: one parameter per `render` option
    """Render one scene with a progress bar; returns the RenderResult."""
    import tempfile

    from mitsuba_ir.io.files import check_writable, refuse_overlap
    from mitsuba_ir.render.core import n_steps, render_scene
    from mitsuba_ir.scene.builder import scene_info
    from mitsuba_ir.scene.geometry import GeometryError, load_mesh, write_ply

    if out.suffix.lower() != ".exr":
        raise CliError(f"output must end in .exr, got {out}")
    from mitsuba_ir.scene.shipped import resolve

    try:
        scene = resolve(scene)
    except FileNotFoundError as exc:
        raise CliError(str(exc)) from None
    _check_defines(scene, defines)
    check_writable(out)  # before any rendering
    refuse_overlap([out], [scene] + ([mesh] if mesh is not None else []))
    if bins < 1:
        raise CliError(f"--bins must be >= 1, got {bins}")
    info = scene_info(scene, defines)  # validates the defaults before any work
    log.info("render %s: band %s, %d bins, %s spp, film %d^2 -> %s", scene, info.band, bins, spp or info.spp,
             info.film_size, out)
    with tempfile.TemporaryDirectory() as tmp:
        if mesh is not None:
            try:
                defines = {**defines, "mesh": str(write_ply(load_mesh(mesh), Path(tmp) / "user_mesh.ply"))}
            except GeometryError as exc:
                raise CliError(str(exc)) from None
        with _progress() as prog:
            task = prog.add_task(label or f"render {scene.name}", total=n_steps(bins))
            res = render_scene(scene, out, defines, variant=variant, spp=spp, bins=bins, allocate=allocate,
                               closed_form_diffuse=closed_form_diffuse,
                               progress=lambda n, d: prog.update(task, advance=n, description=f"{label or scene.name}: {d}"))
    return res


@app.command()
def render(scene: Path = typer.Argument(..., help="Mitsuba XML scene file, or a shipped scene's name (detec_mwir, "
                                         "detec_lwir; see `mitsuba-ir scenes`)"),
           out: Path = typer.Option(..., "-o", "--output", help="output spectral EXR"),
           define: list[str] | None = typer.Option(None, "-D", help="scene default name=value (Mitsuba's -D)"),
           variant: str | None = typer.Option(None, help="Mitsuba variant (default: cuda_ad_spectral if a GPU, else llvm_ad_spectral)"),
           spp: int | None = typer.Option(None, help="samples per pixel per pass (default: the scene's spp)"),
           bins: int = typer.Option(16, help="wavelength bins over the band"),
           mesh: Path | None = typer.Option(None, help="replace the target by this mesh (OBJ/PLY/STL, metres)"),
           allocate: bool = typer.Option(False, help="split the samples between the passes by a pilot estimate of "
                                         "their variance per unit cost (same nominal cost; docs/benchmarks.md)"),
           closed_form_diffuse: bool = typer.Option(True, help="the diffuse layer in closed form where it holds (convex "
                                                    "target, banded_sky, b = 0): no Monte Carlo noise, no pass")) -> None:
    # size: a typer command: one parameter per command-line option
    """Render a scene to at-aperture spectral radiance, W/(m^2 sr nm), as a spectral EXR."""
    res = run_render(scene, out, _parse_defines(define), variant, spp, bins, mesh, allocate=allocate,
                     closed_form_diffuse=closed_form_diffuse)
    console.print(f"wrote {res.path}  ({res.info.band}, {bins} bins, {res.info.film_size}^2 px, "
                  f"passes {', '.join(res.passes)}; skipped {res.skipped or 'none'}; {res.seconds['total']:.1f} s)")


def run_camera_cli(exr: Path, detector: str | None, tau: float, out: Path, alignment: str = "edge_center",
                   thesis_pixel_mtf: bool = False, seed: int = 0, full_well: float | None = None, fmt: str = "exr",
                   allow_band_mismatch: bool = False):
    # size: one parameter per `camera` option
    """Camera stage for one spectral EXR: writes OUT.exr, OUT_irradiance.exr, OUT.png (``fmt`` = ``exr``) or
    OUT.nc (netCDF of :meth:`CameraResult.to_xarray`) and OUT.png (``nc``); returns (result, pixels)."""
    from mitsuba_ir.camera.output import irradiance_path, preview_png, write_exr
    from mitsuba_ir.camera.pipeline import run_camera
    from mitsuba_ir.camera.pixels import named_pixels
    from mitsuba_ir.io.files import atomic_output, check_writable, refuse_overlap
    from mitsuba_ir.io.spectral_exr import read

    if fmt not in ("exr", "nc"):
        raise CliError(f"--format must be exr or nc, got {fmt!r}")
    if out.suffix.lower() != f".{fmt}":
        raise CliError(f"output must end in .{fmt} for --format {fmt}, got {out}")
    outputs = [out, irradiance_path(out), out.with_suffix(".png")] if fmt == "exr" else [out, out.with_suffix(".png")]
    outputs += [pixels_base(out).with_name(pixels_base(out).name + ext) for ext in (".csv", ".json")]
    refuse_overlap(outputs, [exr])  # never overwrite the render (or any input) with an output
    for o in outputs:
        check_writable(o)
    if not tau > 0:
        raise CliError(f"--integration-time must be > 0 s, got {tau}")
    import dataclasses
    import warnings

    from mitsuba_ir.camera.pipeline import SaturationWarning
    from mitsuba_ir.config.scenario import DEFAULT

    if full_well is not None and not (math.isfinite(full_well) and full_well > 0):
        raise CliError(f"--full-well must be finite and > 0 e-, got {full_well}")
    sc = DEFAULT if full_well is None else dataclasses.replace(DEFAULT, full_well_e=full_well)
    img = read(exr)
    if detector is None:
        from mitsuba_ir.config.scenario import BAND_DETECTOR

        band = img.header.band or ""
        if band not in BAND_DETECTOR:
            raise CliError(f"{exr}: header band {band!r} has no default detector; name one with --detector")
        detector = BAND_DETECTOR[band]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SaturationWarning)
        log.info("camera: %s (%s, tau = %g s)", exr.name, detector, tau)
        with (contextlib.nullcontext() if _STATE["quiet"] else err_console.status(f"camera: {exr.name} ({detector}, {tau:g} s)")):
            res = run_camera(img, detector, tau, alignment=alignment, thesis_pixel_mtf=thesis_pixel_mtf, seed=seed,
                             scenario=sc, allow_band_mismatch=allow_band_mismatch)
    for w in caught:
        if issubclass(w.category, SaturationWarning):
            log.warning("%s", w.message)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    if fmt == "exr":
        write_exr(res, out)
    else:
        with atomic_output(out, ".nc") as tmp:
            res.to_xarray().to_netcdf(tmp, engine="h5netcdf")
    preview_png({"signal [e-]": res.signal_e, "SNR": res.snr, "noisy frame [e-]": res.frame},
                out.with_suffix(".png"), f"{exr.name}: {detector}, tau = {tau:g} s")
    return res, {k: v.rc for k, v in named_pixels(img, alignment).items()}


def save_table(rows: list[dict], base: Path) -> list[Path]:
    """Write a printed table also as BASE.csv and BASE.json (atomic; numbers full precision, finite)."""
    import csv
    import io
    import json

    from mitsuba_ir.io.files import require_finite, write_text

    for row in rows:
        for k, v in row.items():
            if isinstance(v, float):
                require_finite(f"{base}: {k}", v)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return [write_text(base.with_name(base.name + ".csv"), buf.getvalue()),  # (not with_suffix: "0.125ms")
            write_text(base.with_name(base.name + ".json"), json.dumps(rows, indent=1) + "\n")]


def pixel_rows(res, pix) -> list[dict]:
    """The named-pixel table: FPA (row, col) 0-based, signal and every noise term [e-], SNR."""
    rows = []
    for name, (r, c) in pix.items():
        row = {"pixel": name, "row": int(r), "col": int(c), "signal_e": float(res.signal_e[r, c])}
        row.update({f"noise_{k}_e": float(v[r, c]) for k, v in res.noise.items()})
        row["snr"] = float(res.snr[r, c])
        rows.append(row)
    return rows


def pixels_base(out: Path) -> Path:
    """Where the camera writes its named-pixel table: OUT_pixels.csv / .json."""
    return out.with_name(out.stem + "_pixels")


def print_pixels(res, pix, title, save: Path | None = None):
    t = Table(title=title)
    for col in ("pixel", "(row, col)", "signal [e-]", "photon", "johnson", "transfer", "total noise [e-]", "SNR"):
        t.add_column(escape(col), justify="right")
    for name, (r, c) in pix.items():
        n = res.noise
        t.add_row(name, f"({r}, {c})", f"{res.signal_e[r, c]:.4g}", f"{n['photon'][r, c]:.4g}",
                  f"{n['johnson'][r, c]:.4g}", f"{n['transfer'][r, c]:.4g}", f"{n['total'][r, c]:.4g}",
                  f"{res.snr[r, c]:.4g}")
    console.print(t)
    if save is not None:
        save_table(pixel_rows(res, pix), save)


@app.command()
@_cleans_up(lambda kw: (Path(kw["out"]).parent, Path(kw["out"]).stem, None))
def camera(exr: Path = typer.Argument(..., help="at-aperture spectral EXR from `mitsuba-ir render`"),
           detector: str | None = typer.Option(None, help="insb or hgcdte (default: the render's band's, MWIR insb, "
                                                  "LWIR hgcdte)"),
           allow_band_mismatch: bool = typer.Option(False, "--allow-band-mismatch",
                                                    help="accept a detector that does not respond to the render's "
                                                         "band (else an error)"),
           integration_time: float = typer.Option(1e-3, help="integration time tau [s]"),
           out: Path = typer.Option(..., "-o", "--output", help="output EXR (also writes OUT.png)"),
           alignment: str = typer.Option("edge_center", help="FPA alignment: edge_center or det_center"),
           thesis_pixel_mtf: bool = typer.Option(False, help="also apply MTF_det x MTF_samp as the thesis' eq. 3.30"),
           seed: int = typer.Option(0, help="seed of the noisy frame"),
           full_well: float | None = typer.Option(None, help="full-well capacity [e-] (default 2e7, a documented "
                                                     "default: the thesis states none)"),
           fmt: str = typer.Option("exr", "--format", help="exr (multi-layer EXR + _irradiance.exr) or nc (netCDF, "
                                   "xarray Dataset with units)")) -> None:
    # size: a typer command: one parameter per command-line option
    """Camera model: MTFs, FPA integration, QE, the seven noise terms, SNR and a noisy frame."""
    if detector is not None and detector.lower() not in ("insb", "hgcdte", "mct"):
        raise CliError(f"--detector must be insb or hgcdte, got {detector!r}")
    res, pix = run_camera_cli(exr, detector, integration_time, out, alignment, thesis_pixel_mtf, seed, full_well, fmt,
                              allow_band_mismatch)
    print_pixels(res, pix, f"{exr.name}: {res.meta['detector']}, tau = {integration_time:g} s", save=pixels_base(out))
    side = f", {out.with_name(out.stem + '_irradiance.exr')}" if fmt == "exr" else ""
    console.print(f"wrote {out}{side}, {out.with_suffix('.png')}, {pixels_base(out)}.csv/.json")


@app.command()
@_cleans_up(lambda kw: (kw["out"], None, None))
def study(out: Path = typer.Option(Path("out/study"), "-o", "--output", help="output folder"),
          thesis: bool = typer.Option(False, "--thesis", help="all of the thesis' stated assumptions on "
                                      "(flat target, tau_atm 0.64/0.54, eq. 3.24 weights, pixel MTF, Table 4.1 cutoffs)"),
          spp: int | None = typer.Option(None, help="samples per pixel per pass (default 64, every pass rendered)"),
          bins: int = typer.Option(16, help="wavelength bins per band"),
          quick: bool = typer.Option(False, help="smoke run: oversampling 2, 8 spp, 4 bins")) -> None:
    """The thesis' 264-configuration SNR study (Tables 4.3-4.15) with the factor ledger and report.html."""
    from mitsuba_ir.analysis.study import n_steps
    from mitsuba_ir.report.study import run_study

    if bins < 1:
        raise CliError(f"--bins must be >= 1, got {bins}")
    if spp is not None and spp < 1:
        raise CliError(f"--spp must be >= 1, got {spp}")
    film = None
    if quick:
        film, spp, bins = 512, spp or 8, 4
    if out.exists() and not out.is_dir():
        raise CliError(f"output {out} exists and is not a folder")
    from rich.progress import TimeRemainingColumn

    with _progress() as prog:
        prog.columns = (*prog.columns, TimeRemainingColumn())
        task = prog.add_task("study", total=n_steps(bins))
        summary = run_study(out, thesis=thesis, spp=spp, bins=bins, film_size=film,
                            progress=lambda n, d: prog.update(task, advance=n, description=f"study: {d}"))
        prog.update(task, completed=n_steps(bins))
    t = Table(title=f"Ledger ({summary['mode']} mode): ours / thesis, geometric mean over each table")
    for col in ("table", "pixel", "detector", "tau [ms]", "default", "--thesis", "product of factors", "measured", "closure"):
        t.add_column(escape(col), justify="right")
    for r in summary["ledger"]:
        t.add_row(r["table"], r["pixel"], r["detector"], f"{r['integration_time_s'] * 1e3:g}", f"{r['ratio']['default']:.3f}",
                  f"{r['ratio']['+table_cutoffs']:.3f}", f"{r['product_of_factors']:.3f}", f"{r['measured_factor']:.3f}",
                  f"{r['closure']:+.3f}")
    console.print(t)
    for band, pix in summary["pixels"].items():
        for name, (r, c, meaning) in pix.items():
            console.print(f"{band} {name}: FPA ({r + 1},{c + 1}) 1-based -- {escape(meaning)}")
    console.print(f"wrote {out / 'snr.csv'}, tables_*.md/csv, ledger.json/csv, figures and {out / 'report.html'} "
                  f"({summary['seconds']['total']:.1f} s)")


@app.command()
@_cleans_up(lambda kw: (kw["out"], None, None))
def retrieve(mwir: Path = typer.Argument(..., help="MWIR spectral EXR from `mitsuba-ir render`"),
             lwir: Path = typer.Argument(..., help="LWIR spectral EXR of the same scene"),
             method: str = typer.Option("parametric", help="parametric (Gaussian spot, 6 parameters), inverse "
                                        "(non-parametric texel field), deconvolve (Wiener per band, then eq. 4.4: a "
                                        "baseline) or thesis (two-band least squares per pixel, eq. 4.4)"),
             case: int = typer.Option(3, help="thesis method: atmosphere known to the estimator: 1 none, 2 tau_atm, "
                                      "3 tau_atm + path (the other methods use case 3)"),
             integration_time: float = typer.Option(1.25e-4, help="integration time [s]"),
             seed: int = typer.Option(0, help="seed of the simulated noisy frames"),
             frames: tuple[Path, Path] | None = typer.Option(None, help="MWIR and LWIR camera EXRs from `mitsuba-ir "
                                                                "camera` (their 'frame' channel) instead of simulated frames"),
             smoothness: float = typer.Option(20.0, help="inverse method: prior std of neighbouring texels' "
                                              "temperature difference [K]"),
             texel: float | None = typer.Option(None, help="inverse method: texel size [m] (default: one FPA "
                                                   "pixel's footprint)"),
             scenes: tuple[Path, Path] | None = typer.Option(None, help="the renders' MWIR and LWIR scene files "
                                                                "(default: the shipped scenes their headers name)"),
             out: Path = typer.Option(Path("out/retrieve"), "-o", "--output", help="output folder")) -> None:
    # size: a typer command: one parameter per command-line option, and its input cross-checks
    """Hot-spot temperature from two bands: simulate the camera (or read its frames), then retrieve the temperature
    and emissivity (maps.exr, profile.csv, summary.json, profile.png against the truth and the thesis' estimator)."""
    from mitsuba_ir.analysis.retrieval import CASES, write_retrieval
    from mitsuba_ir.analysis.retrieval import retrieve as run_retrieve
    from mitsuba_ir.io.spectral_exr import read

    if method not in ("thesis", "parametric", "inverse", "deconvolve"):
        raise CliError(f"--method {method!r}: choose parametric, inverse, deconvolve or thesis")
    if case not in CASES:
        raise CliError(f"--case must be 1, 2 or 3, got {case}")
    if not (math.isfinite(integration_time) and integration_time > 0):
        raise CliError(f"--integration-time must be finite and > 0 s, got {integration_time}")
    if not (math.isfinite(smoothness) and smoothness > 0):
        raise CliError(f"--smoothness must be finite and > 0 K, got {smoothness}")
    if texel is not None and not (math.isfinite(texel) and texel > 0):
        raise CliError(f"--texel must be finite and > 0 m, got {texel}")
    if out.exists() and not out.is_dir():
        raise CliError(f"output {out} exists and is not a folder")
    for f in (mwir, lwir, *(frames or ()), *(scenes or ())):
        if not f.is_file():
            raise CliError(f"{f}: no such file")
    imgs = [read(mwir), read(lwir)]
    hdrs = [i.header for i in imgs]  # validated: one line naming a bad attribute
    bands = [h.band for h in hdrs]
    if bands != ["mwir", "lwir"]:
        raise CliError(f"need an MWIR then an LWIR render, got bands {bands}")
    # the two bands must see one scene through one camera: same film, FPA and geometry
    if imgs[0].radiance.shape[1:] != imgs[1].radiance.shape[1:]:
        raise CliError(f"the renders' films differ: {mwir} is {imgs[0].radiance.shape[2]}x{imgs[0].radiance.shape[1]}, "
                       f"{lwir} {imgs[1].radiance.shape[2]}x{imgs[1].radiance.shape[1]} pixels")
    for name in ("oversampling", "range_m", "image_plane_pixel_m"):
        a0, a1 = getattr(hdrs[0], name), getattr(hdrs[1], name)
        if not math.isclose(a0, a1, rel_tol=1e-6):
            raise CliError(f"the renders differ in {hdrs[0].attribute(name)}: {a0} ({mwir.name}) vs {a1} ({lwir.name})")
    if method == "thesis":
        if frames:
            raise CliError("--frames: not supported with --method thesis (it simulates its frames)")
        res = run_retrieve(*imgs, integration_time_s=integration_time, case=case, seed=seed)
        paths = write_retrieval(res, out)
        sm = res["summary"]
        console.print(f"peak T_eff {sm['peak_temperature_k']:.1f} K (truth {sm['true_temperature_at_peak_pixel_k']:.1f} K), "
                      f"eps' {sm['emissivity_at_peak']:.3f}, RMS along the axis {sm['rms_error_along_axis_k']:.1f} K")
        console.print(f"wrote {', '.join(str(p) for p in paths)}")
        return
    from mitsuba_ir.analysis import inversion

    fr = None
    if frames:
        fr = [_read_frame(f, i, integration_time) for i, f in zip(imgs, frames)]
    with _progress() as prog:
        task = prog.add_task(f"retrieve ({method})", total=None)
        try:
            res = inversion.run(*imgs, method=method, integration_time_s=integration_time, seed=seed, frames=fr,
                                smoothness_k=smoothness, texel_m=texel, scene_xmls=scenes,
                                progress=lambda n: prog.update(task, completed=n,
                                                               description=f"retrieve ({method}): iteration {n}"))
        except ValueError as exc:
            raise CliError(str(exc)) from None
        except KeyError as exc:
            raise CliError(f"spectral EXR lacks the header attribute {exc.args[0]!r}: render it with mitsuba-ir render") from None
    paths = inversion.write(res, out)
    sm = res["summary"]
    pm = lambda v, f: f" +- {v:{f}}" if v is not None else ""  # noqa: E731
    line = (f"peak {sm['peak_temperature_k']:.1f}{pm(sm['peak_temperature_uncertainty_k'], '.1f')} K, "
            f"eps {sm['emissivity']:.3f}{pm(sm['emissivity_uncertainty'], '.3f')}")
    if "true_peak_temperature_k" in sm:
        line += (f" (truth {sm['true_peak_temperature_k']:.1f} K; RMS along the axis {sm['rms_error_along_axis_k']:.1f} K, "
                 f"thesis' estimator {sm['thesis_rms_error_along_axis_k']:.1f} K"
                 + (f"; CRB {sm['crb_peak_temperature_k']:.2f} K)" if "crb_peak_temperature_k" in sm else ")"))
    console.print(line)
    console.print(f"wrote {', '.join(str(p) for p in paths)}")


def _read_frame(path: Path, image, tau: float):
    """The 'frame' channel [e-] of a camera EXR, checked against the render it is paired with: every header
    value the retrieval relies on is copied while the file is open (an OpenEXR header is empty after its
    ``with`` block, which once let a 1 ms frame be retrieved as 0.125 ms: 882 K for a true 800 K) and must be
    present and agree -- integration time, band, the band's detector, FPA size."""
    import numpy as np
    import OpenEXR

    from mitsuba_ir.config.scenario import BAND_DETECTOR

    try:
        with OpenEXR.File(str(path)) as f:
            ch = f.channels()
            hdr = dict(f.header())
            if "frame" not in ch:
                raise CliError(f"--frames {path}: no 'frame' channel (write it with `mitsuba-ir camera`)")
            fr = np.asarray(ch["frame"].pixels, float)
    except CliError:
        raise
    except Exception as exc:
        raise CliError(f"--frames {path}: cannot read it as an EXR ({exc})") from None
    n = int(round(image.radiance.shape[1] / image.header.oversampling))
    if fr.shape != (n, n):
        raise CliError(f"--frames {path}: frame is {fr.shape[1]}x{fr.shape[0]} pixels, the render's FPA {n}x{n}")
    t = hdr.get("mitsubaIR.integration_time_s")
    if t is None:
        raise CliError(f"--frames {path}: no mitsubaIR.integration_time_s in its header (write it with "
                       "`mitsuba-ir camera`)")
    if not abs(float(t) - tau) <= 1e-6 * tau:  # (the header holds a float32)
        raise CliError(f"--frames {path}: integration time {float(t):g} s, not --integration-time {tau:g} s")
    band = image.header.band or ""
    fband = str(hdr.get("mitsubaIR.band", ""))
    if fband != band:
        raise CliError(f"--frames {path}: a frame of band {fband or '(none)'!r}, paired with a {band!r} render")
    det = str(hdr.get("mitsubaIR.detector", ""))
    if band in BAND_DETECTOR and det != BAND_DETECTOR[band]:
        raise CliError(f"--frames {path}: detector {det or '(none)'!r}, but the retrieval models the {band} band "
                       f"with {BAND_DETECTOR[band]!r}")
    if not np.all(np.isfinite(fr)):
        raise CliError(f"--frames {path}: frame holds non-finite values")
    return fr


@app.command()
def scenes(copy_to: Path | None = typer.Option(None, "--copy-to", help="copy the shipped scenes and their data "
                                                  "into this folder (created; existing files are not replaced)")) -> None:
    """List the shipped scenes (names for `mitsuba-ir render NAME`) and where they are; optionally copy them out."""
    import shutil

    from mitsuba_ir.scene.builder import read_defaults
    from mitsuba_ir.scene.shipped import HERE, names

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


@app.command()
@_cleans_up(_sweep_cleanup)
def sweep(spec: Path = typer.Argument(..., help="sweep spec (YAML): grid of Scenario fields, bands, times, render"),
          out: Path = typer.Option(..., "-o", "--output", help="result Dataset: OUT.nc (netCDF) or OUT.zarr"),
          scheduler: str | None = typer.Option(None, help="address of a running Dask scheduler (tcp://host:8786)"),
          workers: int | None = typer.Option(None, help="LocalCluster worker processes (default: cores / 2)")) -> None:
    """Parameter sweep on Dask: one task per scenario, results as an xarray Dataset; resumable (OUT.cache/)."""
    from rich.progress import TimeRemainingColumn

    from mitsuba_ir.analysis.sweep import SweepError, load_spec, run_sweep, summary_figures, tasks
    from mitsuba_ir.io.files import check_writable

    if out.suffix not in (".nc", ".zarr"):
        raise CliError(f"output must end in .nc or .zarr, got {out}")
    if workers is not None and workers < 1:
        raise CliError(f"--workers must be >= 1, got {workers}")
    if scheduler and workers:
        raise CliError("give --scheduler or --workers, not both")
    try:
        sp = load_spec(spec)
    except SweepError as exc:
        raise CliError(str(exc)) from None
    check_writable(out)
    with _progress() as prog:
        prog.columns = (*prog.columns, TimeRemainingColumn())
        task = prog.add_task("sweep", total=len(tasks(sp)))
        ds = run_sweep(sp, out, scheduler=scheduler, workers=workers,
                       progress=lambda d, n, t: prog.update(task, completed=d, description=f"sweep: {t}"))
    figs = summary_figures(ds, out.parent)
    n_err = int((ds["error"] != "").sum())
    console.print(f"wrote {out} ({len(tasks(sp))} tasks, {n_err} failed; cache {out.name}.cache/) and "
                  f"{', '.join(str(f) for f in figs)}")
    if n_err:
        for e in sorted(set(ds["error"].values.ravel()) - {""}):
            log.warning("task failed: %s", e)
    n_sat = int(ds["saturated"].sum())
    if n_sat:
        log.warning("%d of %d named-pixel results reach the full well (variable 'saturated' in %s)", n_sat,
                    ds["saturated"].size, out)


@app.command()
@_cleans_up(lambda kw: (kw["out_dir"], None, None))
def bench(out_dir: Path = typer.Option(Path("bench"), "-o", "--output", help="folder for bench.csv, bench.png, bench.json"),
          quick: bool = typer.Option(False, "--quick", help="a small film, 4 bins, MWIR only (seconds; for the tests)"),
          band: list[str] | None = typer.Option(None, "--band", help="mwir or lwir (repeatable; default both)")) -> None:
    """Accuracy against time in one run: the render + camera route over spp, bins, oversampling, the render's pass
    options and the camera path, against the thesis' method in NumPy; error vs a closed-form reference at the hot
    spot, body and background pixels. Writes a CSV, a Pareto plot (defaults marked) and the run's machine facts."""
    from mitsuba_ir.analysis.bench import CLASSES, grid, run_bench, table, write_outputs
    from mitsuba_ir.io.files import check_writable

    for b in band or []:
        if b not in BANDS_CLI:
            raise CliError(f"--band must be one of {', '.join(BANDS_CLI)}, got {b!r}")
    if out_dir.exists() and not out_dir.is_dir():
        raise CliError(f"--output {out_dir} exists and is not a folder")
    out_dir.mkdir(parents=True, exist_ok=True)
    for name in ("bench.csv", "bench.png", "bench.json"):
        check_writable(out_dir / name)
    n_bands = len(band) if band else (1 if quick else 2)
    with _progress() as prog:
        task = prog.add_task("bench", total=n_bands * (3 + len(grid(quick))))
        state = {"first": True}

        def tick(desc):
            prog.update(task, advance=0 if state["first"] else 1, description=f"bench: {desc}")
            state["first"] = False

        rows, meta = run_bench(quick=quick, bands=band or None, progress=tick)
    t = Table(title=f"accuracy vs CPU time ({meta['machine']})")
    for col in ("band", "configuration", "render CPU [s]", "camera CPU [s]", "x baseline",
                *(f"error {c}" for c in CLASSES)):
        t.add_column(col)
    for r in table(rows):
        t.add_row(*r)
    console.print(t)
    paths = write_outputs(rows, {**meta, "command": "mitsuba-ir bench" + (" --quick" if quick else "")}, out_dir)
    console.print("wrote " + ", ".join(str(p) for p in paths))


BANDS_CLI = ("mwir", "lwir")




def main() -> None:
    import signal
    import threading

    from mitsuba_ir.io import interrupt as _interrupt

    if threading.current_thread() is threading.main_thread():
        # also when started with SIGINT ignored (a background job of a script): Ctrl-C / kill -INT
        # always ends a command with 130 and no output (mitsuba_ir_launch installs one before imports)
        signal.signal(signal.SIGINT, _interrupt.handler)
    from mitsuba_ir.io.spectral_exr import SpectralExrError
    from mitsuba_ir.kernel.llvm import LibLLVMNotFoundError
    from mitsuba_ir.physics.atmosphere import AtmosphereError
    from mitsuba_ir.render.core import RenderError
    from mitsuba_ir.scene.builder import SceneError
    from mitsuba_ir.scene.geometry import GeometryError

    try:
        rv = app(standalone_mode=False)
    except KeyboardInterrupt:
        typer.echo("mitsuba-ir: interrupted", err=True)
        raise SystemExit(130) from None
    except (CliError, RenderError, SceneError, AtmosphereError, GeometryError, SpectralExrError, ValueError,
            LibLLVMNotFoundError) as exc:  # one clear line, exit 2
        typer.echo(f"mitsuba-ir: error: {exc}", err=True)
        raise SystemExit(2) from None
    except typer.Exit as exc:  # --version, --help
        raise SystemExit(exc.exit_code) from None
    except typer.Abort as exc:
        if isinstance(exc.__context__, KeyboardInterrupt) or isinstance(exc.__cause__, KeyboardInterrupt):
            typer.echo("mitsuba-ir: interrupted", err=True)
            raise SystemExit(130) from None
        raise SystemExit(1) from None
    except typer.TyperException as exc:  # usage errors (typer's public base class of its click errors)
        msg = exc.format_message() if hasattr(exc, "format_message") else str(exc)
        if msg:  # (no_args_is_help: the help is the message; no empty "error:" line)
            typer.echo(f"mitsuba-ir: error: {msg}", err=True)
        raise SystemExit(getattr(exc, "exit_code", 2) if msg else 0) from None
    if isinstance(rv, int) and rv:  # typer returns 130 for an interrupt it caught itself
        if rv == 130:
            typer.echo("mitsuba-ir: interrupted", err=True)
        raise SystemExit(rv) from None


if __name__ == "__main__":
    main()
