"""The heating set-up from one :class:`~mitsuba_ir.config.heating.HeatSpec`: the model (grid, skin, beam) and its
run, for ``mitsuba-ir heat`` and the sequences (:mod:`mitsuba_ir.analysis.sequence`)."""
from __future__ import annotations

import dataclasses

from mitsuba_ir.config.heating import HeatSpec
from mitsuba_ir.config.scenario import DEFAULT, Scenario
from mitsuba_ir.physics import heating as H
from mitsuba_ir.scene.builder import observer_dir


def resolved(spec: HeatSpec, sc: Scenario = DEFAULT) -> HeatSpec:
    """``spec`` with its "the scenario's" values (None) filled: the emissivity 1 - rho_spec - rho_diff, the air and
    the surroundings at the body temperature.

    Parameters
    ----------
    spec : HeatSpec
        The set-up.
    sc : Scenario
        The scenario.

    Returns
    -------
    HeatSpec
    """
    return dataclasses.replace(
        spec, emissivity=1 - sc.rho_spec - sc.rho_diff if spec.emissivity is None else spec.emissivity,
        air_k=sc.body_temperature_k if spec.air_k is None else spec.air_k,
        environment_k=sc.body_temperature_k if spec.environment_k is None else spec.environment_k)


def skin_material(spec: HeatSpec) -> H.SkinMaterial:
    """The skin's material: the named one with the spec's overrides (named in the material's name and citation).

    Parameters
    ----------
    spec : HeatSpec
        The set-up.

    Returns
    -------
    SkinMaterial
    """
    if spec.material not in H.MATERIALS:
        raise ValueError(f"material must be one of {', '.join(H.MATERIALS)}, got {spec.material!r}")
    mat = H.MATERIALS[spec.material]
    over = {k: float(v) for k, v in (("conductivity_w_m_k", spec.conductivity_w_m_k), ("density_kg_m3",
            spec.density_kg_m3), ("heat_capacity_j_kg_k", spec.heat_capacity_j_kg_k)) if v is not None}
    if not over:
        return mat
    return dataclasses.replace(mat, **over, name=mat.name + " (overridden: " + ", ".join(over) + ")",
                               citation=mat.citation + "; set here: " + ", ".join(f"{k} {v:g}" for k, v in over.items()))


def heat_setup(spec: HeatSpec, sc: Scenario = DEFAULT, power_w: float | None = None, elevation=None):
    """(grid, skin, beam) of the heating model: the scenario's cylinder (``spec.length_m`` of it about the spot, cells
    of ``spec.spacing_m``), the skin, the beam from the observer's direction (``power_w`` [W] instead of the spec's,
    for a power fit; ``elevation``: the observer's, default the scenario's, or ``(times [s], elevations [deg])`` of a
    moving engagement, the beam swept with it). ValueError naming a bad input.

    Parameters
    ----------
    spec : HeatSpec
        The set-up.
    sc : Scenario
        The scenario.
    power_w : float, optional
        Laser power [W] instead of the spec's.
    elevation : float or tuple, optional
        [deg], or (times [s], elevations [deg]).

    Returns
    -------
    tuple
        (ShellGrid, Skin, Beam).
    """
    s = resolved(spec, sc)
    skin = H.Skin(material=skin_material(s), thickness_m=s.thickness_m, emissivity=s.emissivity,
                  radiating_faces=1 if s.losses else 0, h_w_m2_k=s.h_w_m2_k if s.losses else 0.0,
                  environment_k=s.environment_k, air_k=s.air_k)
    el = sc.elevation_deg if elevation is None else elevation
    swept = isinstance(el, tuple)
    beam = H.Beam(s.power_w if power_w is None else power_w, s.beam_radius_m,  # from the camera
                  direction=tuple(-observer_dir(float(el[1][0] if swept else el))), jitter_m=s.jitter_m,
                  sweep=(tuple(float(t) for t in el[0]), tuple(tuple(-observer_dir(float(e))) for e in el[1]))
                  if swept else None)
    grid = H.ShellGrid.cylinder(sc.target_radius_m, s.length_m, s.spacing_m)
    return grid, skin, beam


def run_heat(spec: HeatSpec, sc: Scenario = DEFAULT, save_every: int | None = None, power_w: float | None = None,
             progress=None, elevation=None) -> H.HeatResult:
    """Run the heating model of ``spec`` from the air's temperature: ``spec.dwell_s`` in steps of ``spec.dt_s``, a
    frame kept every ``save_every`` steps (default: about 100 frames) and the last; ``progress(step, n_steps)``.

    Parameters
    ----------
    spec : HeatSpec
        The set-up.
    sc : Scenario
        The scenario.
    save_every : int, optional
        Steps per kept frame [1].
    power_w : float, optional
        Laser power [W].
    progress : callable, optional
        ``progress(step, n_steps)``.
    elevation : float or tuple, optional
        The observer's elevation [deg] or (times [s], elevations [deg]) (:func:`heat_setup`).

    Returns
    -------
    HeatResult
    """
    grid, skin, beam = heat_setup(spec, sc, power_w, elevation)
    n_steps = max(1, round(spec.dwell_s / spec.dt_s))
    return H.solve(grid, skin, beam, spec.dwell_s, spec.dt_s, alpha=spec.absorptivity, sr_b=0.0, t0_k=skin.air_k,
                   theta=0.5 if spec.crank_nicolson else 1.0,
                   save_every=save_every if save_every is not None else max(1, n_steps // 100), seed=spec.seed,
                   progress=progress)


def heat_inputs(spec: HeatSpec, sc: Scenario = DEFAULT) -> dict:
    """The run's inputs as the heat netCDF records them (every value resolved; the material's, with overrides).

    Parameters
    ----------
    spec : HeatSpec
        The set-up.
    sc : Scenario
        The scenario.

    Returns
    -------
    dict
        The inputs (SI).
    """
    s = resolved(spec, sc)
    grid, skin, beam = heat_setup(spec, sc)
    mat = skin.material
    return dict(power_w=s.power_w, beam_radius_m=s.beam_radius_m,
                absorptivity=s.absorptivity if s.absorptivity is not None
                else "Kirchhoff (SR: eps g(b, theta)/G(b), b = 0)", material=mat.name, material_citation=mat.citation,
                thickness_m=s.thickness_m, conductivity_w_m_k=mat.conductivity_w_m_k, density_kg_m3=mat.density_kg_m3,
                heat_capacity_j_kg_k=mat.heat_capacity_j_kg_k, emissivity=skin.emissivity,
                radiating_faces=skin.radiating_faces, h_w_m2_k=skin.h_w_m2_k, air_k=s.air_k,
                environment_k=s.environment_k, dwell_s=s.dwell_s, dt_s=s.dt_s, spacing_m=s.spacing_m,
                length_m=s.length_m, jitter_m=s.jitter_m, seed=s.seed,
                scheme="Crank-Nicolson" if s.crank_nicolson else "backward Euler", beam_direction=str(beam.direction))
