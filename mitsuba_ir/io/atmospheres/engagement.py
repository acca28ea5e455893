"""Source ``engagement`` (alias ``lowtran7``): LOWTRAN7 run by the project for the scenario's own engagement."""
from __future__ import annotations

from pathlib import Path

from mitsuba_ir.config.scenario import DEFAULT, Scenario
from mitsuba_ir.io.lowtran7 import engagement
from mitsuba_ir.physics.atmosphere import Atmosphere
from mitsuba_ir.physics.sun import SunPosition

DESCRIPTION = "LOWTRAN7 for the scenario's geometry, aerosol, visibility, model atmosphere and sun"


def atmosphere(scenario: Scenario = DEFAULT, cache: Path | None = None) -> Atmosphere:
    """The atmosphere of the scenario's engagement (:func:`mitsuba_ir.physics.atmosphere.for_engagement`): the
    observer -> target path to the scenario's target (its altitude and slant range, along the refracted ray that
    reaches it: zenith 28.38 deg at the default geometry on LOWTRAN's spherical Earth, where the thesis
    states 28.2 and the scene's flat camera looks 28.35 deg from the zenith), the target's altitude, the
    scenario's aerosol, visibility and model atmosphere, and its sun (``sun_zenith_deg`` < 180) with solar
    scattering and the direct sun. LOWTRAN7's runs are cached in ``cache`` (default its cache folder). Raises
    :class:`~mitsuba_ir.physics.lowtran7.Lowtran7Error` (saying what to run) where LOWTRAN7 is not built.

    Parameters
    ----------
    scenario : Scenario
        The engagement.
    cache : Path, optional
        LOWTRAN7's run cache.

    Returns
    -------
    Atmosphere
    """
    sc = scenario
    sun = None
    if sc.sun_zenith_deg < 180.0:
        sun = SunPosition(float(sc.sun_zenith_deg), float(sc.sun_azimuth_deg) % 360.0, int(sc.day_of_year),
                          source=f"scenario: zenith {sc.sun_zenith_deg:g}, azimuth {sc.sun_azimuth_deg:g} deg")
    return engagement(cache, observer_altitude_m=sc.observer_altitude_m, target_altitude_m=sc.target_altitude_m,
                      range_m=sc.slant_range_m, model=sc.model_atmosphere, aerosol=sc.aerosol,
                      visibility_m=sc.visibility_m, sun=sun, los_azimuth_deg=sc.los_azimuth_deg)
