"""The laser-heating set-up as one spec, with one set of defaults, for ``mitsuba-ir heat`` and the sequences.

Data only (no NumPy: the command line reads its defaults for ``--help``). ``None`` means "the scenario's": the skin's
emissivity is the scene's 1 - rho_spec - rho_diff (0.5 at the default scenario), the air and the radiative
surroundings are at the scenario's body temperature, and so is the skin at the start.
:func:`mitsuba_ir.analysis.heat.heat_setup` builds the heating model (grid, skin, beam) from it and
:func:`mitsuba_ir.analysis.heat.run_heat` runs it.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class HeatSpec:
    """The laser and the skin (SI): ``power_w`` [W] at the target, 1/e^2 ``beam_radius_m`` [m], ``absorptivity``
    (None: Kirchhoff's from the emissivity and the Sandford-Robertson b = 0), the skin ``material`` (a key of
    :data:`mitsuba_ir.physics.heating.MATERIALS`) with optional overrides of its conductivity [W/(m K)], density
    [kg/m^3] and heat capacity [J/(kg K)], ``thickness_m`` [m], thermal ``emissivity`` (None: the scene's),
    convection ``h_w_m2_k`` [W/(m^2 K)], ``air_k`` and ``environment_k`` [K] (None: the body temperature),
    ``losses`` (False: no radiation, no convection; the emissivity still sets Kirchhoff's absorptivity); the
    run: ``dwell_s`` [s] in steps of ``dt_s`` [s] (Crank-Nicolson, or backward Euler), a grid of ``spacing_m`` [m]
    cells over ``length_m`` [m] of the axis about the spot (the whole circumference), pointing jitter ``jitter_m``
    [m] rms per axis, one seeded draw per step."""

    power_w: float = 35e3
    beam_radius_m: float = 0.1
    absorptivity: float | None = None
    material: str = "al2024-t3"
    conductivity_w_m_k: float | None = None
    density_kg_m3: float | None = None
    heat_capacity_j_kg_k: float | None = None
    thickness_m: float = 2e-3
    emissivity: float | None = None
    h_w_m2_k: float = 0.0
    air_k: float | None = None
    environment_k: float | None = None
    losses: bool = True
    dwell_s: float = 5.0
    dt_s: float = 0.05
    crank_nicolson: bool = True
    spacing_m: float = 0.01
    length_m: float = 1.0
    jitter_m: float = 0.0
    seed: int = 0


#: the defaults, for options and specs that show them
HEAT_DEFAULTS = HeatSpec()
