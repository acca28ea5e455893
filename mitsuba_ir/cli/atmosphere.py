"""``mitsuba-ir atmosphere``: LOWTRAN7 for an engagement, as netCDF and a figure."""
from __future__ import annotations

from pathlib import Path

import typer

from mitsuba_ir.cli.app import (
    CliError,
    app,
    cleans_up,
    console,
    err_console,
)
from mitsuba_ir.cli.choices import Aerosol, Model, value


@app.command()
@cleans_up(lambda kw: (Path(kw["out"]).parent, Path(kw["out"]).stem, None))
def atmosphere(out: Path = typer.Option(..., "-o", "--output", help="output netCDF (also writes OUT.png)"),
               observer_altitude_m: float = typer.Option(0.0, help="observer altitude [m]"),
               target_altitude_m: float = typer.Option(13.9e3, help="target altitude [m]"),
               zenith_deg: float = typer.Option(28.2, help="line of sight at the observer, from its zenith [deg]"),
               model: Model = typer.Option(Model.midlatitude_summer, help="LOWTRAN model atmosphere"),
               aerosol: Aerosol = typer.Option(Aerosol.maritime, help="LOWTRAN aerosol model"),
               visibility_km: float = typer.Option(23.0, min=0.0, help="meteorological range [km] (0: the "
                                                   "aerosol model's own)")) -> None:
    # size: a typer command: one parameter per command-line option
    """Transmittance and path radiances of the observer -> target and observer -> space paths and the radiance
    arriving at the target from six zenith angles, from LOWTRAN7 run by the project (thermal radiance; no solar
    term yet). The defaults are the thesis' stated engagement: they reproduce the shipped tables."""
    from mitsuba_ir.io import atmosphere_nc
    from mitsuba_ir.io.files import check_writable
    from mitsuba_ir.physics import atmosphere as am
    from mitsuba_ir.physics import lowtran7
    from mitsuba_ir.report.atmosphere import figure

    if out.suffix.lower() != ".nc":
        raise CliError(f"output must end in .nc, got {out}")
    for o in (out, out.with_suffix(".png")):
        check_writable(o)
    ok, why = lowtran7.available()
    if not ok:
        raise CliError(why)
    inputs = dict(observer_altitude_m=observer_altitude_m, target_altitude_m=target_altitude_m,
                  zenith_deg=zenith_deg, model=value(model), aerosol=value(aerosol), visibility_km=visibility_km)
    with err_console.status("LOWTRAN7: 8 paths"):
        atm = am.for_engagement(**inputs)
    atmosphere_nc.write(atm, out, **inputs)
    figure(atm, out.with_suffix(".png"), atm.source.split(" [runs")[0])
    m = atm.band_mean("tau", 3.4e-6, 4.2e-6), atm.band_mean("tau", 8.5e-6, 12e-6)
    console.print(f"band-mean transmittance: {m[0]:.3f} (3.4-4.2 um), {m[1]:.3f} (8.5-12 um)")
    console.print(f"wrote {out}, {out.with_suffix('.png')}")
