"""``mitsuba-ir camera``: a spectral EXR through the camera model (MTFs, FPA, QE, noise, SNR, a noisy frame)."""
from __future__ import annotations

import contextlib
import dataclasses
import math
import warnings
from pathlib import Path

import typer
from rich.table import Table

from mitsuba_ir.cli import motion_options as MO
from mitsuba_ir.cli import plans
from mitsuba_ir.cli import readout_options as R
from mitsuba_ir.cli.app import (
    STATE,
    CliError,
    app,
    console,
    contract,
    err_console,
    log,
)
from mitsuba_ir.cli.choices import Agc, Alignment, CameraFormat, Detector, OutputLevel, Preset, value
from mitsuba_ir.config.scenario import CAMERA_INTEGRATION_TIME_S, DEFAULT
from mitsuba_ir.io.optional import require


def check_camera_options(inputs: list[Path], tau: float, out: Path, full_well: float | None, fmt: str,
                         png: bool = True, readout=None, scenario_fields: dict | None = None):
    # size: one parameter per checked option
    """The camera's option checks, before any work (one line each, exit 2): the output's suffix and folder, no
    output overwriting an input, tau > 0 [s], the full well > 0 [e-]; returns the Scenario with the full well (over
    a camera preset's ``scenario_fields``; ``readout``: a real array's, whose fixed-pattern maps are a side output)."""
    from mitsuba_ir.io.camera_exr import fixed_pattern_path, irradiance_path  # lazy: loads NumPy; --help does not
    from mitsuba_ir.io.files import check_writable, refuse_overlap  # lazy: loads NumPy; --help does not

    if out.suffix.lower() != f".{fmt}":
        raise CliError(f"output must end in .{fmt} for --format {fmt}, got {out}")
    if fmt == "nc":  # before any work: the analysis extra's netCDF writer

        require("xarray", "camera --format nc")
        require("h5netcdf", "camera --format nc")
    outputs = [out, irradiance_path(out)] if fmt == "exr" else [out]
    outputs += [fixed_pattern_path(out)] if fmt == "exr" and readout is not None else []
    outputs += [out.with_suffix(".png")] if png else []
    outputs += [pixels_base(out).with_name(pixels_base(out).name + ext) for ext in (".csv", ".json")]
    refuse_overlap(outputs, inputs)  # never overwrite the render (or any input) with an output
    for o in outputs:
        check_writable(o)
    if not (math.isfinite(tau) and tau > 0):
        raise CliError(f"--integration-time must be finite and > 0 s, got {tau}")
    if full_well is not None and not (math.isfinite(full_well) and full_well > 0):
        raise CliError(f"--full-well must be finite and > 0 e-, got {full_well}")
    sc = dataclasses.replace(DEFAULT, **(scenario_fields or {}))
    return sc if full_well is None else dataclasses.replace(sc, full_well_e=full_well)


def run_camera_cli(exr: Path, detector: str | None, tau: float, out: Path, alignment: str = "edge_center",
                   thesis_pixel_mtf: bool = False, seed: int = 0, full_well: float | None = None, fmt: str = "exr",
                   allow_band_mismatch: bool = False, image=None, png: bool = True, scenario=None, readout=None,
                   scenario_fields: dict | None = None, output_level: str = "electrons", agc: str = "plateau",
                   motion=None):
    # size: one parameter per `camera` option
    """Camera stage for one spectral EXR (or ``image``, a SpectralImage already in memory, named ``exr``): writes
    OUT.exr and OUT_irradiance.exr (``fmt`` = ``exr``) or OUT.nc (netCDF of :meth:`CameraResult.to_xarray`), and
    OUT.png unless ``png`` is false; ``scenario``: what :func:`check_camera_options` returned when the caller ran
    the checks already (``simulate``, before its render); returns (result, pixels)."""
    from mitsuba_ir.camera.model import SaturationWarning  # lazy: loads NumPy; --help does not
    from mitsuba_ir.camera.pipeline import default_detector, run_camera  # lazy: loads NumPy; --help does not
    from mitsuba_ir.camera.pixels import named_pixels  # lazy: loads NumPy; --help does not
    from mitsuba_ir.io.spectral_exr import read  # lazy: loads NumPy; --help does not
    from mitsuba_ir.report.camera import write_camera  # lazy: loads NumPy; --help does not
    from mitsuba_ir.report.tables import pixel_rows, write_table  # lazy: loads NumPy; --help does not

    sc = scenario if scenario is not None else check_camera_options([exr], tau, out, full_well, fmt, png, readout,
                                                                    scenario_fields)
    img = read(exr) if image is None else image
    if detector is None:
        try:
            detector = default_detector(img)
        except ValueError as exc:
            raise CliError(f"{exr}: {exc} with --detector") from None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SaturationWarning)
        log.info("camera: %s (%s, tau = %g s)", exr.name, detector, tau)
        with (contextlib.nullcontext() if STATE["quiet"] else err_console.status(f"camera: {exr.name} ({detector}, {tau:g} s)")):
            res = run_camera(img, detector, tau, alignment=alignment, thesis_pixel_mtf=thesis_pixel_mtf, seed=seed,
                             scenario=sc, allow_band_mismatch=allow_band_mismatch, readout=readout,
                             output_level=output_level, agc=agc, motion=motion)
    say_warnings(caught)
    write_camera(res, out, fmt, png, f"{exr.name}: {detector}, tau = {tau:g} s")
    pix = {k: v.rc for k, v in named_pixels(img, alignment).items()}
    write_table(pixel_rows(res, pix), pixels_base(out))
    return res, pix


def say_warnings(caught) -> None:
    """A saturation warning as a log line; any other warning as Python shows it."""
    from mitsuba_ir.camera.model import SaturationWarning  # lazy: loads NumPy; --help does not

    for w in caught:
        if issubclass(w.category, SaturationWarning):
            log.warning("%s", w.message)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)


def pixels_base(out: Path) -> Path:
    """Where the camera writes its named-pixel table: OUT_pixels.csv / .json."""
    return out.with_name(out.stem + "_pixels")


def print_pixels(res, pix, title) -> None:
    """Print the named pixels' signal, main noise terms and SNR."""
    t = Table(title=title)
    for col in ("pixel", "FPA (row, col), 0-based", "signal [e-]", "photon", "johnson", "transfer", "total noise [e-]", "SNR"):
        t.add_column(col, justify="right")
    for name, (r, c) in pix.items():
        n = res.noise
        t.add_row(name, f"({r}, {c})", f"{res.signal_e[r, c]:.4g}", f"{n['photon'][r, c]:.4g}",
                  f"{n['johnson'][r, c]:.4g}", f"{n['transfer'][r, c]:.4g}", f"{n['total'][r, c]:.4g}",
                  f"{res.snr[r, c]:.4g}")
    console.print(t)


@app.command()
@contract(plans.camera)
def camera(exr: Path = typer.Argument(..., help="at-aperture spectral EXR from `mitsuba-ir render`"),
           detector: Detector | None = typer.Option(None, case_sensitive=False, help="focal-plane array; mct is "
                                                       "hgcdte (default: the render's band's, MWIR insb, LWIR hgcdte)"),
           allow_band_mismatch: bool = typer.Option(False, "--allow-band-mismatch",
                                                    help="accept a detector that does not respond to the render's "
                                                         "band (else an error)"),
           integration_time: float = typer.Option(CAMERA_INTEGRATION_TIME_S, help="integration time tau [s]"),
           out: Path = typer.Option(..., "-o", "--output", help="output EXR (also writes OUT.png)"),
           alignment: Alignment = typer.Option(Alignment.edge_center, help="FPA alignment"),
           thesis_pixel_mtf: bool = typer.Option(False, help="also apply MTF_det x MTF_samp as the thesis' eq. 3.30"),
           seed: int = typer.Option(0, help="seed of the noisy frame"),
           full_well: float | None = typer.Option(None, help="full-well capacity [e-] (default 2e7, a documented "
                                                     "default: the thesis states none)"),
           fmt: CameraFormat = typer.Option(CameraFormat.exr, "--format", case_sensitive=False,
                                            help="exr (multi-layer EXR + _irradiance.exr) or nc (netCDF, xarray "
                                                 "Dataset with units)"),
           png: bool = typer.Option(True, help="write the OUT.png preview (signal, SNR, frame; 0.1 CPU s)"),
           preset: Preset = R.PRESET, adc_bits: int | None = R.ADC_BITS,
           conversion_gain_uv_per_e: float | None = R.CONVERSION_GAIN, prnu_percent: float | None = R.PRNU,
           dsnu_e: float | None = R.DSNU, dead_pixel_rate: float | None = R.DEAD, nuc: str | None = R.NUC,
           defect_map: Path | None = R.DEFECT_MAP, readout_fields: str | None = R.READOUT,
           output_level: OutputLevel = R.OUTPUT_LEVEL, agc: Agc = R.AGC, los_rate_urad_s: str | None = MO.LOS_RATE,
           jitter_psd: Path | None = MO.JITTER_PSD, row_time_us: float | None = MO.ROW_TIME) -> None:
    # size: a typer command: one parameter per command-line option
    """Camera model: MTFs, FPA integration, QE, the seven noise terms, SNR and a noisy frame; with a real array
    (--preset, --adc-bits ...) its fixed pattern, ADC, NUC and display too; with a moving line of sight
    (--los-rate-urad-s, --jitter-psd, --row-time-us) its smear, jitter blur and rolling shutter."""
    fmt = value(fmt)
    readout, fields = R.camera_readout(preset, adc_bits, conversion_gain_uv_per_e, prnu_percent, dsnu_e,
                                       dead_pixel_rate, nuc, output_level, defect_map, readout_fields)
    motion = MO.camera_motion(los_rate_urad_s, jitter_psd, row_time_us)
    res, pix = run_camera_cli(exr, value(detector), integration_time, out, value(alignment), thesis_pixel_mtf, seed,
                              full_well, fmt, allow_band_mismatch, png=png, readout=readout, scenario_fields=fields,
                              output_level=value(output_level), agc=value(agc), motion=motion)
    print_pixels(res, pix, f"{exr.name}: {res.header.detector}, tau = {integration_time:g} s")
    print_readout(res)
    console.print(f"wrote {', '.join(str(p) for p in written(out, fmt, png, readout is not None))}")


def print_readout(res) -> None:
    """A real array's line: the ADC, the codes' range, the NUC's bad pixels, the output level."""
    h = res.header
    if res.dn is None:
        return
    console.print(f"real array: {h.adc_bits}-bit ADC, {1 / h.dn_per_e:.4g} e-/DN; frame codes {int(res.dn.min())}-"
                  f"{int(res.dn.max())} DN" + (f"; NUC at {h.nuc_temperatures_k} K, {h.bad_pixels} bad pixels "
                                                 "replaced" if h.nuc_temperatures_k else "; no NUC")
                  + f"; the frame channel holds {h.output_level}")


def written(out: Path, fmt: str, png: bool, fpn: bool = False) -> list:
    """The camera's outputs, as the 'wrote' line names them."""
    from mitsuba_ir.io.camera_exr import fixed_pattern_path, irradiance_path  # lazy: loads NumPy; --help does not

    side = ([irradiance_path(out)] + ([fixed_pattern_path(out)] if fpn else [])) if fmt == "exr" else []
    return [out, *side, *([out.with_suffix(".png")] if png else []), f"{pixels_base(out)}.csv/.json"]
