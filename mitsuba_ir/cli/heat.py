"""``mitsuba-ir heat``: the laser heating the skin, T(x, t), as netCDF, a figure and (optionally) a texture."""
from __future__ import annotations

from pathlib import Path

import typer

from mitsuba_ir.cli import plans
from mitsuba_ir.cli.app import CliError, app, console, contract, log, progress_bar
from mitsuba_ir.cli.choices import SkinMaterialName, value
from mitsuba_ir.config.heating import HEAT_DEFAULTS as HEAT
from mitsuba_ir.config.heating import HeatSpec


@app.command()
@contract(plans.heat)
def heat(out: Path = typer.Option(..., "-o", "--output", help="output netCDF (also writes OUT.png)"),
         power_w: float = typer.Option(HEAT.power_w, min=0.0, help="laser power at the target [W] (the default "
                                       "passes 800 K at ~5 s)"),
         beam_radius_m: float = typer.Option(HEAT.beam_radius_m, min=1e-4, help="beam 1/e^2 radius at the target [m]"),
         absorptivity: float = typer.Option(HEAT.absorptivity, min=0.0, max=1.0, help="laser absorptivity (default: "
                                            "Kirchhoff's from the surface's Sandford-Robertson parameters)"),
         material: SkinMaterialName = typer.Option(SkinMaterialName(HEAT.material), help="skin material (cited room-temperature "
                                                   "properties)"),
         thickness_m: float = typer.Option(HEAT.thickness_m, min=1e-5, help="skin thickness [m]"),
         conductivity_w_m_k: float = typer.Option(None, min=1e-6, help="overrides the material's k [W/(m K)]"),
         density_kg_m3: float = typer.Option(None, min=1e-6, help="overrides the material's density [kg/m^3]"),
         heat_capacity_j_kg_k: float = typer.Option(None, min=1e-6, help="overrides the material's c [J/(kg K)]"),
         emissivity: float = typer.Option(HEAT.emissivity, min=0.0, max=1.0, help="thermal emissivity of the skin "
                                          "(default: the scene's, 1 - rho_spec - rho_diff = 0.5)"),
         h_w_m2_k: float = typer.Option(HEAT.h_w_m2_k, min=0.0, help="convective loss coefficient [W/(m^2 K)]"),
         air_k: float = typer.Option(HEAT.air_k, min=1.0, help="air and skin temperature at the start [K] (default: "
                                     "the scenario's body temperature, 300 K)"),
         environment_k: float = typer.Option(HEAT.environment_k, min=0.0, help="radiative surroundings [K] "
                                             "(default: the body temperature)"),
         dwell_s: float = typer.Option(HEAT.dwell_s, min=1e-6, help="laser dwell [s]"),
         dt_s: float = typer.Option(HEAT.dt_s, min=1e-6, help="time step [s] (any step is stable)"),
         spacing_m: float = typer.Option(HEAT.spacing_m, min=1e-4, help="grid cell [m]"),
         length_m: float = typer.Option(HEAT.length_m, min=1e-3, help="stretch of the missile's axis computed, "
                                        "about the spot [m] (the whole circumference always)"),
         jitter_m: float = typer.Option(HEAT.jitter_m, min=0.0, help="rms pointing jitter per axis [m], one draw "
                                        "per step"),
         seed: int = typer.Option(HEAT.seed, help="seed of the jitter"),
         no_losses: bool = typer.Option(not HEAT.losses, "--no-losses", help="no radiation and no convection"),
         crank_nicolson: bool = typer.Option(HEAT.crank_nicolson, "--crank-nicolson/--backward-euler",
                                             help="time stepping"),
         texture: Path = typer.Option(None, help="also write the last frame as a temperature_map texture (.npy) "
                                      "over the default missile mesh's UVs")) -> None:
    # size: a typer command: one parameter per command-line option (they make one HeatSpec, shared with sequence)
    """Laser heating of the missile's skin: a thin shell on the target's cylinder (periodic around, insulated ends)
    under a Gaussian beam from the observer's direction, with conduction, radiation and convection, implicit in
    time (Newton for T^4). Writes T(time, y, x) [K], peak_temperature_k(time) and the energy ledger per step."""
    spec = HeatSpec(power_w=power_w, beam_radius_m=beam_radius_m, absorptivity=absorptivity, material=value(material),
                    thickness_m=thickness_m, conductivity_w_m_k=conductivity_w_m_k, density_kg_m3=density_kg_m3,
                    heat_capacity_j_kg_k=heat_capacity_j_kg_k, emissivity=emissivity, h_w_m2_k=h_w_m2_k, air_k=air_k,
                    environment_k=environment_k, losses=not no_losses, dwell_s=dwell_s, dt_s=dt_s,
                    crank_nicolson=crank_nicolson, spacing_m=spacing_m, length_m=length_m, jitter_m=jitter_m,
                    seed=seed)
    res = _run(spec, out)
    _write(res, spec, out, texture)
    pk, g = res.peak_temperature_k, res.grid
    resid = float(max(abs(res.energy_residual()))) if len(res.ledger["absorbed_j"]) else 0.0
    console.print(f"peak skin temperature {pk[-1]:.1f} K after {dwell_s:g} s ({g.nx} x {g.ny} cells of "
                  f"{g.dx * 1e3:.1f} x {g.dy * 1e3:.1f} mm, {max(1, round(dwell_s / dt_s))} steps; energy balance "
                  f"within {resid:.1e} of each step's largest energy term)")
    console.print(f"wrote {out}, {out.with_suffix('.png')}" + (f", {texture}" if texture else ""))


def _run(spec, out: Path):
    """The heating run of ``spec`` with a progress bar; a melting skin is a warning naming the netCDF's variable."""
    import warnings  # lazy: loaded when the command runs, not for --help

    from mitsuba_ir.analysis.heat import heat_setup, run_heat  # lazy: loads NumPy only where it is used
    from mitsuba_ir.physics import heating as H  # lazy: loaded when the command runs, not for --help

    try:
        grid, _, _ = heat_setup(spec)
    except ValueError as exc:
        raise CliError(_option_names(str(exc))) from None
    if grid.nx * grid.ny > 400_000:
        raise CliError(f"{grid.nx} x {grid.ny} cells: more than 400000; use a larger --spacing-m or --length-m")
    try:
        with progress_bar() as prog, warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", H.MeltingWarning)
            task = prog.add_task("heat", total=max(1, round(spec.dwell_s / spec.dt_s)))
            res = run_heat(spec, progress=lambda i, n: prog.update(task, completed=i))
    except (ValueError, RuntimeError) as exc:
        raise CliError(_option_names(str(exc))) from None
    for w in caught:
        if issubclass(w.category, H.MeltingWarning):
            log.warning("%s (variable above_solidus in %s)", w.message, out)
    return res


def _write(res, spec, out: Path, texture: Path | None) -> None:
    """The netCDF with the run's inputs, the figure, and the last frame as a texture over the default mesh's UVs."""
    import numpy as np  # lazy: loads NumPy only where it is used

    from mitsuba_ir.analysis.heat import heat_inputs  # lazy: loads NumPy only where it is used
    from mitsuba_ir.config.scenario import DEFAULT  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.io import heat_nc  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.io.files import atomic_output  # lazy: loads NumPy only where it is used
    from mitsuba_ir.physics import heating as H  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.report.heat import figure  # lazy: loads matplotlib only where it is used
    from mitsuba_ir.scene.builder import DetecConfig  # lazy: loads NumPy only where it is used

    heat_nc.write(res, out, **heat_inputs(spec))
    figure(res, out.with_suffix(".png"))
    if texture is not None:
        tex = H.texture(res, -1, DEFAULT.target_length_m, DEFAULT.hotspot_height_m, DetecConfig().segments)
        with atomic_output(texture, ".npy") as tmp:
            np.save(tmp, tex)


def _option_names(message: str) -> str:
    """The heating model's message with its parameter names as this command's options (dt_s -> --dt-s)."""
    import re  # lazy: loaded when the command runs, not for --help

    return re.sub(r"\b(dt_s|dwell_s|spacing_m|length_m|power_w|radius_m|thickness_m)\b",
                  lambda m: "--" + {"radius_m": "beam_radius_m"}.get(m.group(1), m.group(1)).replace("_", "-"), message)
