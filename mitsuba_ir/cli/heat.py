"""``mitsuba-ir heat``: the laser heating the skin, T(x, t), as netCDF, a figure and (optionally) a texture."""
from __future__ import annotations

from pathlib import Path

import typer

from mitsuba_ir.cli import plans
from mitsuba_ir.cli.app import CliError, app, console, contract, log, progress_bar
from mitsuba_ir.cli.choices import SkinMaterialName, value


@app.command()
@contract(plans.heat)
def heat(out: Path = typer.Option(..., "-o", "--output", help="output netCDF (also writes OUT.png)"),
         power_w: float = typer.Option(35e3, min=0.0, help="laser power at the target [W] (the default passes 800 K "
                                       "at ~5 s)"),
         beam_radius_m: float = typer.Option(0.1, min=1e-4, help="beam 1/e^2 radius at the target [m]"),
         absorptivity: float = typer.Option(None, min=0.0, max=1.0, help="laser absorptivity (default: "
                                            "Kirchhoff's from the surface's Sandford-Robertson parameters)"),
         material: SkinMaterialName = typer.Option(SkinMaterialName.al2024_t3, help="skin material (cited "
                                                   "room-temperature properties)"),
         thickness_m: float = typer.Option(2e-3, min=1e-5, help="skin thickness [m]"),
         conductivity_w_m_k: float = typer.Option(None, min=1e-6, help="overrides the material's k [W/(m K)]"),
         density_kg_m3: float = typer.Option(None, min=1e-6, help="overrides the material's density [kg/m^3]"),
         heat_capacity_j_kg_k: float = typer.Option(None, min=1e-6, help="overrides the material's c [J/(kg K)]"),
         emissivity: float = typer.Option(None, min=0.0, max=1.0, help="thermal emissivity of the skin (default: "
                                          "the scene's, 1 - rho_spec - rho_diff = 0.5)"),
         h_w_m2_k: float = typer.Option(0.0, min=0.0, help="convective loss coefficient [W/(m^2 K)]"),
         air_k: float = typer.Option(300.0, min=1.0, help="air and body temperature at the start [K]"),
         environment_k: float = typer.Option(300.0, min=0.0, help="radiative surroundings [K]"),
         dwell_s: float = typer.Option(5.0, min=1e-6, help="laser dwell [s]"),
         dt_s: float = typer.Option(0.05, min=1e-6, help="time step [s] (any step is stable)"),
         spacing_m: float = typer.Option(0.01, min=1e-4, help="grid cell [m]"),
         length_m: float = typer.Option(1.0, min=1e-3, help="stretch of the missile's axis computed, about the "
                                        "spot [m] (the whole circumference always)"),
         jitter_m: float = typer.Option(0.0, min=0.0, help="rms pointing jitter per axis [m], one draw per step"),
         seed: int = typer.Option(0, help="seed of the jitter"),
         no_losses: bool = typer.Option(False, "--no-losses", help="no radiation and no convection"),
         crank_nicolson: bool = typer.Option(True, "--crank-nicolson/--backward-euler", help="time stepping"),
         texture: Path = typer.Option(None, help="also write the last frame as a temperature_map texture (.npy) "
                                      "over the default missile mesh's UVs")) -> None:
    # size: a typer command: one parameter per command-line option
    """Laser heating of the missile's skin: a thin shell on the target's cylinder (periodic around, insulated ends)
    under a Gaussian beam from the observer's direction, with conduction, radiation and convection, implicit in
    time (Newton for T^4). Writes T(time, y, x) [K], peak_temperature_k(time) and the energy ledger per step."""
    import dataclasses
    import warnings

    from mitsuba_ir.config.scenario import DEFAULT
    from mitsuba_ir.io import heat_nc
    from mitsuba_ir.io.files import atomic_output
    from mitsuba_ir.physics import heating as H
    from mitsuba_ir.scene.builder import DetecConfig, observer_dir

    sc = DEFAULT
    mat = H.MATERIALS[value(material)]
    over = {k: v for k, v in (("conductivity_w_m_k", conductivity_w_m_k), ("density_kg_m3", density_kg_m3),
                              ("heat_capacity_j_kg_k", heat_capacity_j_kg_k)) if v is not None}
    if over:
        mat = dataclasses.replace(mat, **over, name=mat.name + " (overridden: " + ", ".join(over) + ")")
    eps = (1 - sc.rho_spec - sc.rho_diff) if emissivity is None else emissivity
    # --no-losses: no radiating face and no convection; the emissivity stays, for Kirchhoff's laser absorptivity
    # (zeroing it once switched the laser off: 300.0 K under 35 kW)
    skin = H.Skin(material=mat, thickness_m=thickness_m, emissivity=eps, radiating_faces=0 if no_losses else 1,
                  h_w_m2_k=0.0 if no_losses else h_w_m2_k, environment_k=environment_k, air_k=air_k)
    beam = H.Beam(power_w, beam_radius_m, direction=tuple(-observer_dir(sc.elevation_deg)), jitter_m=jitter_m)
    try:
        grid = H.ShellGrid.cylinder(sc.target_radius_m, length_m, spacing_m)
    except ValueError as exc:
        raise CliError(_option_names(str(exc))) from None
    if grid.nx * grid.ny > 400_000:
        raise CliError(f"{grid.nx} x {grid.ny} cells: more than 400000; use a larger --spacing-m or --length-m")
    n_steps = max(1, round(dwell_s / dt_s))
    melt = []
    try:
        with progress_bar() as prog, warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", H.MeltingWarning)
            task = prog.add_task("heat", total=n_steps)
            res = H.solve(grid, skin, beam, dwell_s, dt_s, alpha=absorptivity, sr_b=0.0, t0_k=air_k,
                          theta=0.5 if crank_nicolson else 1.0, save_every=max(1, n_steps // 100), seed=seed,
                          progress=lambda i, n: prog.update(task, completed=i))
            melt = [w for w in caught if issubclass(w.category, H.MeltingWarning)]
    except (ValueError, RuntimeError) as exc:
        raise CliError(_option_names(str(exc))) from None
    for w in melt:
        log.warning("%s (variable above_solidus in %s)", w.message, out)
    inputs = dict(power_w=power_w, beam_radius_m=beam_radius_m, absorptivity=absorptivity if absorptivity is not None
                  else "Kirchhoff (SR: eps g(b, theta)/G(b), b = 0)", material=mat.name, material_citation=mat.citation,
                  thickness_m=thickness_m, conductivity_w_m_k=mat.conductivity_w_m_k, density_kg_m3=mat.density_kg_m3,
                  heat_capacity_j_kg_k=mat.heat_capacity_j_kg_k, emissivity=skin.emissivity,
                  radiating_faces=skin.radiating_faces, h_w_m2_k=skin.h_w_m2_k,
                  air_k=air_k, environment_k=environment_k, dwell_s=dwell_s, dt_s=dt_s, spacing_m=spacing_m,
                  length_m=length_m, jitter_m=jitter_m, seed=seed, scheme="Crank-Nicolson" if crank_nicolson
                  else "backward Euler", beam_direction=str(beam.direction))
    heat_nc.write(res, out, **inputs)
    _figure(res, out.with_suffix(".png"))
    if texture is not None:
        cfg = DetecConfig()
        import numpy as np

        tex = H.texture(res, -1, sc.target_length_m, sc.hotspot_height_m, cfg.segments)
        with atomic_output(texture, ".npy") as tmp:
            np.save(tmp, tex)
    pk = res.peak_temperature_k
    resid = float(max(abs(res.energy_residual()))) if len(res.ledger["absorbed_j"]) else 0.0
    console.print(f"peak skin temperature {pk[-1]:.1f} K after {dwell_s:g} s ({grid.nx} x {grid.ny} cells of "
                  f"{grid.dx * 1e3:.1f} x {grid.dy * 1e3:.1f} mm, {n_steps} steps; energy balance within "
                  f"{resid:.1e} of each step's largest energy term)")
    console.print(f"wrote {out}, {out.with_suffix('.png')}" + (f", {texture}" if texture else ""))


def _option_names(message: str) -> str:
    """The heating model's message with its parameter names as this command's options (dt_s -> --dt-s)."""
    import re

    return re.sub(r"\b(dt_s|dwell_s|spacing_m|length_m|power_w|radius_m|thickness_m)\b",
                  lambda m: "--" + {"radius_m": "beam_radius_m"}.get(m.group(1), m.group(1)).replace("_", "-"), message)


def _figure(res, path: Path) -> Path:
    """T_peak(t) and the last frame's field on the unwrapped skin."""
    from mitsuba_ir.io.figures import save_png, subplots

    g = res.grid
    fig, ax = subplots(1, 2, figsize=(12, 4.2))
    ax[0].plot(res.times_s, res.peak_temperature_k, "C3-")
    ax[0].set_xlabel("time [s]")
    ax[0].set_ylabel("peak skin temperature [K]")
    ax[0].grid(True, alpha=0.3)
    im = ax[1].imshow(res.T[-1], origin="lower", aspect="equal", cmap="inferno",
                      extent=(g.x_m[0] - g.dx / 2, g.x_m[-1] + g.dx / 2, g.y_m[0] - g.dy / 2, g.y_m[-1] + g.dy / 2))
    ax[1].set_xlabel("around the skin from the line facing the observer [m]")
    ax[1].set_ylabel("along the axis [m]")
    ax[1].set_title(f"t = {res.times_s[-1]:g} s", fontsize=9)
    fig.colorbar(im, ax=ax[1], label="K")
    fig.tight_layout()
    return save_png(fig, path)
