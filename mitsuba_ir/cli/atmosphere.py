"""``mitsuba-ir atmosphere``: LOWTRAN7 for an engagement, as netCDF and a figure."""
from __future__ import annotations

from pathlib import Path

import typer

from mitsuba_ir.cli import plans
from mitsuba_ir.cli.app import (
    CliError,
    app,
    console,
    contract,
    err_console,
    progress_bar,
)
from mitsuba_ir.cli.choices import Aerosol, Model, value


def sun_from_options(datetime_iso, lat, lon, sun_zenith_deg, sun_azimuth_deg, no_sun, day_of_year=0):
    """The :class:`~mitsuba_ir.physics.sun.SunPosition` the options name: ``--datetime`` + ``--lat`` + ``--lon``
    (NREL SPA), or ``--sun-zenith-deg`` + ``--sun-azimuth-deg``, or none with ``--no-sun``; none of them: the thesis'
    stated noon (July 14, 2007, 12:00 PDT, Vandenberg AFB). A mixture is one usage error."""
    from mitsuba_ir.physics import sun  # lazy: loaded when the command runs, not for --help

    by_time = [x is not None for x in (datetime_iso, lat, lon)]
    by_angle = [x is not None for x in (sun_zenith_deg, sun_azimuth_deg)]
    if sum([any(by_time), any(by_angle), bool(no_sun)]) > 1:
        raise CliError("give one of --datetime/--lat/--lon, --sun-zenith-deg/--sun-azimuth-deg or --no-sun")
    if no_sun:
        return None
    try:
        if any(by_time):
            if not all(by_time):
                raise CliError("--datetime needs --lat and --lon (and they need it)")
            return sun.position(datetime_iso, lat, lon)
        if any(by_angle):
            if not all(by_angle):
                raise CliError("--sun-zenith-deg needs --sun-azimuth-deg (and it needs it)")
            return sun.SunPosition(sun_zenith_deg, sun_azimuth_deg % 360.0, day_of_year,
                                   source=f"given: zenith {sun_zenith_deg:g}, azimuth {sun_azimuth_deg:g} deg")
        return sun.thesis_noon()
    except ValueError as exc:
        raise CliError(str(exc)) from None


def zenith_from_options(zenith_deg, range_m, elevation_deg, observer_altitude_m, target_altitude_m) -> dict:
    """The line of sight: ``{"zenith_deg": z}`` from ``--zenith-deg`` (apparent, at the observer) or 90 -
    ``--elevation-deg``, or ``{"range_m": r}`` from ``--range-m`` (the engagement then looks along the refracted ray
    that reaches the target at that range; a range no straight line spans refused here, before any run); default
    the thesis' zenith 28.2 deg."""
    from mitsuba_ir.physics import atmosphere as am  # lazy: loaded when the command runs, not for --help

    given = [x is not None for x in (zenith_deg, range_m, elevation_deg)]
    if sum(given) > 1:
        raise CliError("give one of --zenith-deg, --range-m and --elevation-deg")
    if range_m is not None:
        try:
            am.line_of_sight_zenith_deg(observer_altitude_m, target_altitude_m, range_m)
        except am.AtmosphereError as exc:
            raise CliError(str(exc)) from None
        return {"range_m": range_m}
    if elevation_deg is not None:
        return {"zenith_deg": 90.0 - elevation_deg}
    return {"zenith_deg": 28.2 if zenith_deg is None else zenith_deg}


@app.command()
@contract(plans.atmosphere)
def atmosphere(out: Path = typer.Option(..., "-o", "--output", help="output netCDF (also writes OUT.png)"),
               observer_altitude_m: float = typer.Option(None, min=0.0, help="observer altitude [m] (default 0)"),
               target_altitude_m: float = typer.Option(None, min=0.0, max=100e3, help="target altitude [m] "
                                                       "(default 13900, the thesis')"),
               zenith_deg: float = typer.Option(None, min=0.0, max=89.99, help="line of sight at the observer, "
                                                "from its zenith [deg] (default 28.2, the thesis')"),
               range_m: float = typer.Option(None, min=1.0, help="slant range to the target [m] (sets the zenith "
                                             "angle: spherical Earth, the refracted ray that reaches the target)"),
               elevation_deg: float = typer.Option(None, min=0.01, max=90.0, help="line of sight above the "
                                                   "horizon [deg]"),
               los_azimuth_deg: float = typer.Option(40.0, help="line of sight's azimuth, east of north [deg]"),
               datetime_iso: str = typer.Option(None, "--datetime", help="ISO 8601 time with its UTC offset "
                                                "(e.g. 2007-07-14T12:00:00-07:00); with --lat and --lon"),
               lat: float = typer.Option(None, min=-90.0, max=90.0, help="site latitude, north [deg]"),
               lon: float = typer.Option(None, min=-180.0, max=360.0, help="site longitude, east [deg]"),
               sun_zenith_deg: float = typer.Option(None, min=0.0, max=180.0, help="sun's zenith angle [deg]"),
               sun_azimuth_deg: float = typer.Option(None, help="sun's azimuth, east of north [deg]"),
               day_of_year: int = typer.Option(0, min=0, max=366, help="with the sun's angles: the day (Sun-Earth "
                                               "distance; 0: mean distance)"),
               no_sun: bool = typer.Option(False, "--no-sun", help="thermal radiance only (the shipped tables' "
                                           "mode): no solar scattering, no direct sun"),
               model: Model = typer.Option(Model.midlatitude_summer, help="LOWTRAN model atmosphere"),
               aerosol: Aerosol = typer.Option(Aerosol.maritime, help="LOWTRAN aerosol model"),
               visibility_m: float = typer.Option(23e3, min=0.0, help="meteorological range of the aerosol [m] "
                                                  "(0: the aerosol model's own)"),
               scene_dir: Path = typer.Option(None, help="also write the DETEC scenes of this engagement here "
                                              "(detec_mwir.xml, detec_lwir.xml with this atmosphere and, in "
                                              "daylight, its sun) for render/simulate"),
               trajectory: Path = typer.Option(None, help="a moving engagement (YAML: range_m, aspect_deg, "
                                               "target_altitude_m as [start, end] with duration_s, or file: a CSV "
                                               "of positions; docs/moving.md): LOWTRAN7 for every frame's path, "
                                               "OUT.nc on a time axis with the geometry per frame"),
               frames: int = typer.Option(100, min=1, max=10000, help="with --trajectory: the frames, equal steps "
                                          "ending at the trajectory's end")) -> None:
    # size: a typer command: one parameter per command-line option
    """Transmittance and path radiances of the observer -> target and observer -> space paths, the radiance
    arriving at the target from six zenith angles and the direct sun there, from LOWTRAN7 run by the project.
    The defaults are the thesis' stated engagement and conditions (section 4.1: July 14, 2007, noon PDT,
    Vandenberg AFB, maritime 23 km): with --no-sun they reproduce the shipped tables."""
    from mitsuba_ir.io import atmosphere_nc, lowtran7  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.physics.atmosphere import AtmosphereError  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.report.atmosphere import figure  # lazy: loads matplotlib only where it is used

    if trajectory is not None:
        return _track(out, trajectory, frames, dict(zenith_deg=zenith_deg, range_m=range_m, elevation_deg=elevation_deg,
                                                    observer_altitude_m=observer_altitude_m,
                                                    target_altitude_m=target_altitude_m, scene_dir=scene_dir),
                      sun_from_options(datetime_iso, lat, lon, sun_zenith_deg, sun_azimuth_deg, no_sun, day_of_year),
                      dict(model=value(model), aerosol=value(aerosol), visibility_m=visibility_m))
    observer_altitude_m = 0.0 if observer_altitude_m is None else observer_altitude_m
    target_altitude_m = 13.9e3 if target_altitude_m is None else target_altitude_m
    _check_options(out, observer_altitude_m, target_altitude_m, scene_dir)
    los = zenith_from_options(zenith_deg, range_m, elevation_deg, observer_altitude_m, target_altitude_m)
    sun = sun_from_options(datetime_iso, lat, lon, sun_zenith_deg, sun_azimuth_deg, no_sun, day_of_year)
    inputs = dict(observer_altitude_m=observer_altitude_m, target_altitude_m=target_altitude_m, **los,
                  model=value(model), aerosol=value(aerosol), visibility_m=visibility_m,
                  los_azimuth_deg=los_azimuth_deg)
    with err_console.status("LOWTRAN7: the engagement's paths"):
        try:
            atm = lowtran7.engagement(None, **inputs, sun=sun)
        except AtmosphereError as exc:  # no line of sight reaches the target at that range
            raise CliError(str(exc)) from None
    atmosphere_nc.write(atm, out, **inputs, sun=sun.source if sun is not None else "none")
    figure(atm, out.with_suffix(".png"), atm.source.split(" [runs")[0])
    _print_summary(atm, sun)
    for note in (n for n in atm.notes if n.startswith("line of sight")):
        console.print(note)
    console.print(f"wrote {out}, {out.with_suffix('.png')}")
    if scene_dir is not None:
        paths = write_engagement_scenes(scene_dir, atm, observer_altitude_m, target_altitude_m, los, los_azimuth_deg)
        console.print(f"wrote {', '.join(str(q) for q in paths if q.suffix == '.xml')} (sun: "
                      f"{'yes' if atm.sunlit else 'no, ' + ('night' if sun is not None else '--no-sun')})")


def _track(out: Path, trajectory: Path, frames: int, geometry_options: dict, sun, conditions: dict) -> None:
    """``--trajectory``: the trajectory read and checked (and the options it replaces refused) before any run, then
    LOWTRAN7 for every frame's path with a progress bar; OUT.nc (:mod:`mitsuba_ir.io.track`) and OUT.png."""
    import dataclasses  # lazy: loaded when the command runs, not for --help
    import os  # lazy: loaded when the command runs, not for --help

    import numpy as np  # lazy: the command modules load for --help without NumPy

    from mitsuba_ir.config.scenario import BANDS, DEFAULT  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.io import lowtran7, track  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.io.trajectory import load_trajectory  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.physics.atmosphere import AtmosphereError  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.physics.trajectory import TrajectoryError  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.report.atmosphere import track_figure  # lazy: loads matplotlib only where it is used

    given = [f"--{k.replace('_', '-')}" for k, v in geometry_options.items() if v is not None]
    if given:
        raise CliError(f"--trajectory sets the geometry of every frame: drop {', '.join(given)}")
    if out.suffix.lower() != ".nc":
        raise CliError(f"output must end in .nc, got {out}")
    sc = dataclasses.replace(DEFAULT, model_atmosphere=conditions["model"], aerosol=conditions["aerosol"],
                             visibility_m=conditions["visibility_m"])
    try:
        tr = load_trajectory(trajectory, sc)
    except TrajectoryError as exc:
        raise CliError(f"--trajectory: {exc}") from None
    t0, t1 = float(tr.time_s[0]), float(tr.time_s[-1])
    times = t0 + (t1 - t0) * np.arange(1, frames + 1) / frames if t1 > t0 else np.full(frames, t0)
    geometry = tr.geometry(times, sun)
    ok, why = lowtran7.available()
    if not ok:
        raise CliError(why)
    cpu = sum(os.times()[:4])  # this process and its LOWTRAN7 runs
    try:
        with progress_bar() as prog:
            task = prog.add_task("LOWTRAN7: every frame's path", total=frames)
            atms = track.frame_atmospheres(geometry, sc, sun, progress=lambda i: prog.update(task, completed=i + 1))
    except AtmosphereError as exc:  # a frame's target that no refracted ray reaches
        raise CliError(str(exc)) from None
    track.write(geometry, atms, out, tr.source)
    track_figure(geometry, atms, out.with_suffix(".png"), tr.source)
    tau = {b: [track.band_mean(a, "tau", band) for a in (atms[0], atms[-1])] for b, band in BANDS.items()}
    console.print(f"{frames} frames over {times[0]:g}..{times[-1]:g} s: range {geometry.range_m[0]:.0f} -> "
                  f"{geometry.range_m[-1]:.0f} m, elevation {geometry.elevation_deg[0]:.2f} -> "
                  f"{geometry.elevation_deg[-1]:.2f} deg, aspect {geometry.aspect_deg[0]:.1f} -> "
                  f"{geometry.aspect_deg[-1]:.1f} deg")
    console.print("band-mean transmittance: " + ", ".join(f"{a:.3f} -> {b:.3f} ({name})" for name, (a, b) in
                                                           tau.items())
                  + f"; {sum(os.times()[:4]) - cpu:.1f} CPU s for the frames' paths")
    console.print(f"wrote {out}, {out.with_suffix('.png')}")


def _check_options(out: Path, observer_altitude_m: float, target_altitude_m: float, scene_dir) -> None:
    """Before any work: a .nc output and its figure writable, the observer below the target, no DETEC scenes to
    replace in --scene-dir, LOWTRAN7 built here."""
    from mitsuba_ir.io import lowtran7  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.io.files import check_writable  # lazy: loads NumPy only where it is used

    if out.suffix.lower() != ".nc":
        raise CliError(f"output must end in .nc, got {out}")
    if not observer_altitude_m < target_altitude_m:
        raise CliError(f"--observer-altitude-m ({observer_altitude_m:g}) must be below --target-altitude-m "
                       f"({target_altitude_m:g})")
    for o in (out, out.with_suffix(".png")):
        check_writable(o)
    _check_scene_dir(scene_dir)
    ok, why = lowtran7.available()
    if not ok:
        raise CliError(why)


def _print_summary(atm, sun) -> None:
    """The band-mean transmittances and, with a sun, its position, the direct irradiance at the target and the
    solar share of the target path radiance, per band."""
    import numpy as np  # lazy: the command modules load for --help without NumPy

    m = atm.band_mean("tau", 3.4e-6, 4.2e-6), atm.band_mean("tau", 8.5e-6, 12e-6)
    console.print(f"band-mean transmittance: {m[0]:.3f} (3.4-4.2 um), {m[1]:.3f} (8.5-12 um)")
    if sun is None:
        return
    bands = [np.linspace(3.4e-6, 4.2e-6, 801), np.linspace(8.5e-6, 12e-6, 801)]
    e = [float(np.trapezoid(atm.solar_irradiance_at(lam), lam)) for lam in bands]
    sp = [float(np.trapezoid(np.interp(lam, atm.wavelength_m, atm.solar_path_target), lam)
                / np.trapezoid(atm.path_radiance(lam), lam)) for lam in bands]
    console.print(f"sun: zenith {sun.zenith_deg:.2f} deg, azimuth {sun.azimuth_deg:.2f} deg ({sun.source}); "
                  f"direct at the target {e[0]:.3g} W/m^2 (3.4-4.2 um), {e[1]:.3g} W/m^2 (8.5-12 um); "
                  f"solar share of the target path radiance {sp[0]:.1%} / {sp[1]:.1%}")


def _check_scene_dir(directory) -> None:
    if directory is not None and any((Path(directory) / f"detec_{b}.xml").exists() for b in ("mwir", "lwir")):
        raise CliError(f"{directory} already holds DETEC scenes: not replacing them (choose another --scene-dir)")


def write_engagement_scenes(directory: Path, atm, observer_altitude_m: float, target_altitude_m: float,
                            los: dict, los_azimuth_deg: float) -> list:
    """The DETEC scenes (Table 4.1's target and camera) seen along this line of sight (``los``: ``zenith_deg`` or
    ``range_m``, as :func:`zenith_from_options`): the ground range follows from the altitudes and the zenith angle
    or the range (the scene's flat geometry), the slant range from both; the scene keeps ``atm``'s tables and
    sun."""
    import dataclasses  # lazy: loaded when the command runs, not for --help
    import math  # lazy: loaded when the command runs, not for --help

    from mitsuba_ir.config.scenario import DEFAULT  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.scene.builder import DetecConfig, write_scene_files  # lazy: loads NumPy only where it is used

    dh = target_altitude_m - observer_altitude_m
    ground = math.sqrt(los["range_m"] ** 2 - dh * dh) if "range_m" in los else dh * math.tan(math.radians(
        los["zenith_deg"]))
    sc = dataclasses.replace(DEFAULT, observer_altitude_m=observer_altitude_m, target_altitude_m=target_altitude_m,
                             ground_range_m=ground, los_azimuth_deg=los_azimuth_deg
                             ).with_consistent_geometry({"ground_range_m"})  # the slant range follows
    _check_scene_dir(directory)
    return write_scene_files(directory, DetecConfig(scenario=sc, atmosphere=atm, los_azimuth_deg=los_azimuth_deg))
