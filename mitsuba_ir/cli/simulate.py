"""``mitsuba-ir simulate``: render + camera in one process (one start-up, no spectral EXR written and read back)."""
from __future__ import annotations

import warnings
from pathlib import Path

import typer

from mitsuba_ir.cli import motion_options as MO
from mitsuba_ir.cli import plans
from mitsuba_ir.cli import readout_options as R
from mitsuba_ir.cli.app import (
    CliError,
    app,
    console,
    contract,
    parse_defines,
)
from mitsuba_ir.cli.camera import (
    check_camera_options,
    pixels_base,
    print_pixels,
    print_readout,
    say_warnings,
    written,
)
from mitsuba_ir.cli.choices import Agc, Alignment, CameraFormat, Detector, OutputLevel, Preset, value
from mitsuba_ir.cli.render import compiled_notice, render_session
from mitsuba_ir.config.scenario import CAMERA_INTEGRATION_TIME_S
from mitsuba_ir.scene.shipped import resolve


@app.command()
@contract(plans.simulate)
def simulate(scene: Path = typer.Argument(..., help="Mitsuba XML scene file, or a shipped scene's name (detec_mwir, "
                                           "detec_lwir)"),
             out: Path = typer.Option(..., "-o", "--output", help="the camera's output (.exr, or .nc with --format nc)"),
             define: list[str] | None = typer.Option(None, "-D", help="scene default name=value (Mitsuba's -D)"),
             spp: int | None = typer.Option(None, min=1, help="samples per pixel per pass (default: the scene's spp)"),
             bins: int = typer.Option(16, min=1, help="wavelength bins over the band"),
             mesh: Path | None = typer.Option(None, help="replace the target by this mesh (OBJ/PLY/STL, metres)"),
             variant: str | None = typer.Option(None, help="Mitsuba variant (default: cuda_ad_spectral if a GPU, "
                                                "else llvm_ad_spectral)"),
             save_render: Path | None = typer.Option(None, help="also write the spectral render to this EXR "
                                                     "(what `mitsuba-ir render` writes)"),
             detector: Detector | None = typer.Option(None, case_sensitive=False, help="focal-plane array (default: "
                                                      "the band's, MWIR insb, LWIR hgcdte)"),
             integration_time: float = typer.Option(CAMERA_INTEGRATION_TIME_S, help="integration time tau [s]"),
             alignment: Alignment = typer.Option(Alignment.edge_center, help="FPA alignment"),
             seed: int = typer.Option(0, help="seed of the noisy frame"),
             full_well: float | None = typer.Option(None, help="full-well capacity [e-] (default 2e7)"),
             fmt: CameraFormat = typer.Option(CameraFormat.exr, "--format", case_sensitive=False,
                                              help="exr (multi-layer EXR + _irradiance.exr) or nc (netCDF)"),
             png: bool = typer.Option(True, help="write the OUT.png preview (signal, SNR, frame; 0.1 CPU s)"),
             preset: Preset = R.PRESET, adc_bits: int | None = R.ADC_BITS,
             conversion_gain_uv_per_e: float | None = R.CONVERSION_GAIN, prnu_percent: float | None = R.PRNU,
             dsnu_e: float | None = R.DSNU, dead_pixel_rate: float | None = R.DEAD, nuc: str | None = R.NUC,
             defect_map: Path | None = R.DEFECT_MAP, readout_fields: str | None = R.READOUT,
             output_level: OutputLevel = R.OUTPUT_LEVEL, agc: Agc = R.AGC,
             los_rate_urad_s: str | None = MO.LOS_RATE, jitter_psd: Path | None = MO.JITTER_PSD,
             row_time_us: float | None = MO.ROW_TIME) -> None:
    # size: a typer command: the options of `render` and `camera` together
    """Render a scene and put it through the camera in one process: the same numbers as `render` then `camera`
    with the same options (tested), without a second start-up and the spectral EXR's write and read."""

    from mitsuba_ir.camera.pipeline import CameraOptions  # lazy: loads NumPy; --help does not
    from mitsuba_ir.camera.pixels import named_pixels  # lazy: loads NumPy; --help does not
    from mitsuba_ir.render.core import RenderOptions  # lazy: loads NumPy; --help does not
    from mitsuba_ir.report.camera import write_camera  # lazy: loads NumPy; --help does not
    from mitsuba_ir.report.tables import pixel_rows, write_table  # lazy: loads NumPy; --help does not

    fmt, alignment, detector = value(fmt), value(alignment), value(detector)
    defines = parse_defines(define)
    try:
        scene_path = resolve(scene)
    except FileNotFoundError as exc:
        raise CliError(str(exc)) from None
    inputs = [scene_path] + ([mesh] if mesh is not None else [])
    readout, fields = R.camera_readout(preset, adc_bits, conversion_gain_uv_per_e, prnu_percent, dsnu_e,
                                       dead_pixel_rate, nuc, output_level, defect_map, readout_fields)
    motion = MO.camera_motion(los_rate_urad_s, jitter_psd, row_time_us)
    sc = check_camera_options(inputs, integration_time, out, full_well, fmt, png, readout, fields)  # before the render
    if save_render is not None and save_render.resolve() == out.resolve():
        raise CliError(f"--save-render {save_render} is the camera's output")
    sim = _run(scene, scene_path, save_render, defines, bins, mesh, detector, integration_time,
               RenderOptions(variant=variant, spp=spp, bins=bins, closed_form_diffuse=True, closed_form_specular=True),
               CameraOptions(alignment=alignment, seed=seed, scenario=sc, readout=readout,
                             output_level=value(output_level), agc=value(agc), motion=motion))
    cam = sim.camera
    write_camera(cam, out, fmt, png, f"{scene_path.name}: {cam.header.detector}, tau = {integration_time:g} s")
    pix = {k: v.rc for k, v in named_pixels(sim.render.image, alignment).items()}
    write_table(pixel_rows(cam, pix), pixels_base(out))
    print_pixels(cam, pix, f"{scene_path.name}: {cam.header.detector}, tau = {integration_time:g} s")
    print_readout(cam)
    console.print("wrote " + ", ".join(str(p) for p in ([save_render] if save_render else [])
                                       + written(out, fmt, png, readout is not None)))


def _run(scene, scene_path, save_render, defines, bins, mesh, detector, integration_time, render_options,
         camera_options):
    # size: the command's inputs to the one library call, passed through
    """The library's :func:`~mitsuba_ir.analysis.simulate.simulate` inside a render session (progress, mesh,
    notices); the camera's saturation said as a log line."""
    from mitsuba_ir.analysis.simulate import simulate as run_simulation  # lazy: loads NumPy; --help does not
    from mitsuba_ir.camera.model import SaturationWarning  # lazy: loads NumPy; --help does not

    with render_session(scene, save_render, defines, bins, mesh) as (xml, defs, progress), \
            warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SaturationWarning)
        try:
            sim = run_simulation(xml, detector, integration_time, defs, render_options, camera_options,
                                 out_render=save_render, progress=progress)
        except ValueError as exc:
            raise CliError(f"{scene_path}: {exc} with --detector" if "default detector" in str(exc) else str(exc)) from None
    say_warnings(caught)
    compiled_notice(sim.render)
    return sim
