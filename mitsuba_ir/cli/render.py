"""``mitsuba-ir render``: a scene to at-aperture spectral radiance (a spectral EXR)."""
from __future__ import annotations

import contextlib
import tempfile
from pathlib import Path

import typer

from mitsuba_ir.cli import plans
from mitsuba_ir.cli.app import (
    CliError,
    app,
    console,
    contract,
    log,
    notice,
    parse_defines,
    progress_bar,
)
from mitsuba_ir.kernel.runtime import kernel_cache_dir, kernel_cache_is_cold
from mitsuba_ir.scene.info import check_overrides, scene_info
from mitsuba_ir.scene.shipped import resolve


def check_defines(scene: Path, defines: dict) -> None:
    """-D names must be defaults the scene's objects use (checked before anything starts): one line listing them
    (:func:`mitsuba_ir.scene.info.check_overrides`)."""
    check_overrides(scene, defines)


def run_render(scene: Path, out: Path, defines: dict, variant=None, spp=None, bins=16, mesh=None, label=None,
               allocate: bool = False, closed_form_diffuse: bool = False, closed_form_specular: bool = False):
    # size: one parameter per `render` option
    """Render one scene with a progress bar; returns the RenderResult."""
    from mitsuba_ir.render.core import render_scene  # lazy: loads NumPy; --help does not

    with render_session(scene, out, defines, bins, mesh, label) as (scene_path, defs, progress):
        res = render_scene(scene_path, out, defs, variant=variant, spp=spp, bins=bins, allocate=allocate,
                           closed_form_diffuse=closed_form_diffuse, closed_form_specular=closed_form_specular,
                           progress=progress)
    compiled_notice(res)
    return res


@contextlib.contextmanager
def render_session(scene: Path, out: Path | None, defines: dict, bins: int, mesh=None, label=None):
    """What a command does around a render: the output and the -D values checked before any work, a user's mesh as
    the scene's, the first run's kernel-compile notice, a progress bar. Yields (the scene's path, its -D values,
    the ``progress(advance, description)`` callback)."""
    from mitsuba_ir.io.files import check_writable, refuse_overlap  # lazy: loads NumPy; --help does not
    from mitsuba_ir.render.core import n_steps  # lazy: loads NumPy; --help does not
    from mitsuba_ir.scene.geometry import GeometryError, load_mesh, write_ply  # lazy: loads NumPy; --help does not

    if out is not None and out.suffix.lower() != ".exr":
        raise CliError(f"output must end in .exr, got {out}")
    try:
        scene = resolve(scene)
    except FileNotFoundError as exc:
        raise CliError(str(exc)) from None
    check_defines(scene, defines)
    if out is not None:  # (None: the image stays in memory, for `simulate`)
        check_writable(out)  # before any rendering
        refuse_overlap([out], [scene] + ([mesh] if mesh is not None else []))
    info = scene_info(scene, defines)  # validates the defaults before any work
    log.info("render %s: band %s, %d bins, film %d^2 -> %s", scene, info.band, bins, info.film_size, out)
    with tempfile.TemporaryDirectory() as tmp:
        if mesh is not None:
            try:
                defines = {**defines, "mesh": str(write_ply(load_mesh(mesh), Path(tmp) / "user_mesh.ply"))}
            except GeometryError as exc:
                raise CliError(str(exc)) from None
        if kernel_cache_is_cold():
            notice(f"first run on this machine: Dr.Jit compiles the render's kernels (a few seconds per band; kept "
                   f"in {kernel_cache_dir()} for later runs)")
        with progress_bar() as prog:
            try:
                sun = scene_info(scene, defines).has_sun
            except ValueError:
                sun = False  # render_scene says what is wrong
            task = prog.add_task(label or f"render {scene.name}", total=n_steps(bins, sun))
            yield scene, defines, lambda n, d: prog.update(task, advance=n, description=f"{label or scene.name}: {d}")


def compiled_notice(res) -> None:
    """Say how many Dr.Jit kernels a render compiled (kept for later runs)."""
    from mitsuba_ir.kernel.runtime import kernel_cache_dir  # lazy: loaded when the command runs, not for --help

    if res.kernels.get("compiled"):
        notice(f"compiled {res.kernels['compiled']} Dr.Jit kernel(s) in {res.kernels['compile_s']:.1f} s (kept in "
               f"{kernel_cache_dir()}: later runs load them)")


@app.command()
@contract(plans.render)
def render(scene: Path = typer.Argument(..., help="Mitsuba XML scene file, or a shipped scene's name (detec_mwir, "
                                         "detec_lwir; see `mitsuba-ir scenes`)"),
           out: Path = typer.Option(..., "-o", "--output", help="output spectral EXR"),
           define: list[str] | None = typer.Option(None, "-D", help="scene default name=value (Mitsuba's -D)"),
           variant: str | None = typer.Option(None, help="Mitsuba variant (default: cuda_ad_spectral if a GPU, else llvm_ad_spectral)"),
           spp: int | None = typer.Option(None, min=1, help="samples per pixel per pass (default: the scene's spp)"),
           bins: int = typer.Option(16, min=1, help="wavelength bins over the band"),
           mesh: Path | None = typer.Option(None, help="replace the target by this mesh (OBJ/PLY/STL, metres)"),
           allocate: bool = typer.Option(False, help="split the samples between the passes by a pilot estimate of "
                                         "their variance per unit cost (same nominal cost; docs/benchmarks.md)"),
           closed_form_diffuse: bool = typer.Option(True, help="the diffuse layer in closed form where it holds (convex "
                                                    "target, banded_sky, b = 0): no Monte Carlo noise, no pass"),
           closed_form_specular: bool = typer.Option(True, help="the specular layer from a table of the BSDF's lobe "
                                                     "over the sky where it holds (convex target, banded_sky "
                                                     "interpolating its profiles, constant emissivity): no pass per "
                                                     "bin")) -> None:
    # size: a typer command: one parameter per command-line option
    """Render a scene to at-aperture spectral radiance, W/(m^2 sr nm), as a spectral EXR."""
    res = run_render(scene, out, parse_defines(define), variant, spp, bins, mesh, allocate=allocate,
                     closed_form_diffuse=closed_form_diffuse, closed_form_specular=closed_form_specular)
    console.print(f"wrote {res.path}  ({res.info.band}, {bins} bins, {res.info.film_size}^2 px, "
                  f"passes {', '.join(res.passes)}; skipped {res.skipped or 'none'}; {res.seconds['total']:.1f} s)")
