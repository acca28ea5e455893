"""The atmosphere of every frame of a moving engagement, and the engagement's track as a CF-1.10 netCDF.

:func:`frame_atmospheres` runs LOWTRAN7 for each frame's own path (:func:`mitsuba_ir.io.lowtran7.engagement` with
the frame's observer and target altitudes and range: the refracted ray that reaches the target, its line-of-sight
azimuth for the sun's scattering): direct runs, not an interpolation between cached grid nodes, so the per-frame
atmosphere carries no interpolation error. Frames with the same path share their runs (LOWTRAN's run cache is keyed
by the card deck: a still engagement runs once), and the radiance arriving at the target depends on its altitude
alone, so a frame at an altitude already run costs only its two line-of-sight paths and the ray's solve
(measured in ``docs/moving.md``).

:func:`to_dataset` stacks the frames' atmospheres (:func:`mitsuba_ir.io.atmosphere_nc.to_dataset`) on a ``time``
dimension, with the engagement's geometry per frame as coordinates on ``time`` (``range_m``, ``elevation_deg``,
``aspect_deg``, ``los_azimuth_deg``, the altitudes, the rates, the sun's angles) and the band means of the
transmittance and the target path's radiance per band.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mitsuba_ir.config.scenario import BANDS, DEFAULT, Scenario
from mitsuba_ir.io.atmosphere_nc import to_dataset as atmosphere_dataset
from mitsuba_ir.io.files import write_netcdf
from mitsuba_ir.io.lowtran7 import engagement
from mitsuba_ir.io.optional import require
from mitsuba_ir.io.provenance import cf_attributes

#: the geometry's fields written as coordinates on ``time``: (units, long name)
GEOMETRY_COORDS = {
    "range_m": ("m", "observer -> target distance"),
    "ground_range_m": ("m", "horizontal observer -> target distance"),
    "elevation_deg": ("degree", "line of sight above the horizontal at the observer"),
    "aspect_deg": ("degree", "line of sight against the plane normal to the target's axis (0 broadside)"),
    "los_azimuth_deg": ("degree", "line of sight's azimuth, east of north"),
    "observer_altitude_m": ("m", "observer altitude"),
    "target_altitude_m": ("m", "target altitude"),
    "los_rate_rad_s": ("rad s-1", "line of sight's angular rate"),
    "range_rate_m_s": ("m s-1", "range rate (> 0 receding)"),
    "sun_zenith_deg": ("degree", "sun's zenith angle"),
    "sun_relative_azimuth_deg": ("degree", "sun's azimuth minus the line of sight's"),
}


def _key(geometry, i: int) -> tuple:
    """Frame ``i``'s path: the values LOWTRAN's decks hold (heights to 0.1 mm, the range to 1 mm, the azimuth)."""
    return (round(float(geometry.observer_altitude_m[i]), 4), round(float(geometry.target_altitude_m[i]), 4),
            round(float(geometry.range_m[i]), 3), round(float(geometry.los_azimuth_deg[i]), 3))


def frame_atmospheres(geometry, scenario: Scenario = DEFAULT, sun=None, cache: Path | None = None,
                      progress=None) -> list:
    """Each frame's :class:`~mitsuba_ir.physics.atmosphere.Atmosphere` (see the module's notes): the scenario's
    model atmosphere, aerosol and visibility; ``sun`` a :class:`~mitsuba_ir.physics.sun.SunPosition` or None.

    Parameters
    ----------
    geometry : EngagementGeometry
        The frames' geometry.
    scenario : Scenario
        The conditions (model atmosphere, aerosol, visibility).
    sun : SunPosition, optional
        The sun.
    cache : Path, optional
        LOWTRAN7's run cache.
    progress : callable, optional
        ``progress(i)`` after frame ``i``.

    Returns
    -------
    list of Atmosphere
    """
    done = {}
    out = []
    for i in range(len(geometry)):
        k = _key(geometry, i)
        if k not in done:
            done[k] = engagement(cache, observer_altitude_m=k[0], target_altitude_m=k[1], range_m=k[2],
                                 los_azimuth_deg=k[3], model=scenario.model_atmosphere, aerosol=scenario.aerosol,
                                 visibility_m=scenario.visibility_m, sun=sun)
        out.append(done[k])
        if progress is not None:
            progress(i)
    return out


def band_mean(atm, name: str, band) -> float:
    """The mean of ``atm``'s ``name`` (``tau`` or ``path_target``) over ``band``'s wavelengths (801 points).

    Parameters
    ----------
    atm : Atmosphere
        The atmosphere.
    name : str
        ``tau`` or ``path_target``.
    band : Band
        The band.

    Returns
    -------
    float
        [1] or [W m-2 sr-1 m-1].
    """
    lam = np.linspace(band.lo_m, band.hi_m, 801)
    return float(np.mean(np.interp(lam, atm.wavelength_m, getattr(atm, name))))


def to_dataset(geometry, atmospheres: list, source: str = ""):
    """The track: the frames' atmospheres on ``time`` with the geometry as coordinates (see the module's notes).

    Parameters
    ----------
    geometry : EngagementGeometry
        The frames' geometry.
    atmospheres : list of Atmosphere
        One per frame (:func:`frame_atmospheres`).
    source : str
        The trajectory's description.

    Returns
    -------
    xarray.Dataset
    """
    xr = require("xarray", "the engagement's track as netCDF")
    if len(atmospheres) != len(geometry):
        raise ValueError(f"one atmosphere per frame: {len(atmospheres)} for {len(geometry)} frames")
    frames = []
    for atm in atmospheres:
        d = atmosphere_dataset(atm)
        frames.append(d.drop_vars([v for v in d.data_vars if v.startswith("solar_path")]))
    ds = xr.concat(frames, dim="time", data_vars="all", coords="minimal", compat="override",
                   combine_attrs="override")  # the variables' units and names (every frame's are the same)
    ds = ds.assign_coords(time=("time", np.asarray(geometry.time_s, float),
                                {"units": "s", "long_name": "time since the engagement's start", "axis": "T"}))
    for name, (units, long_name) in GEOMETRY_COORDS.items():
        v = getattr(geometry, name)
        if v is not None:
            ds = ds.assign_coords({name: ("time", np.asarray(v, float), {"units": units, "long_name": long_name})})
    for b in BANDS.values():
        lo, hi = b.lo_m * 1e6, b.hi_m * 1e6
        ds[f"transmittance_{b.name}"] = ("time", [band_mean(a, "tau", b) for a in atmospheres],
                                         {"units": "1", "long_name": f"observer -> target transmittance, mean over "
                                                                     f"{lo:g}-{hi:g} um"})
        ds[f"path_radiance_target_{b.name}"] = ("time", [band_mean(a, "path_target", b) for a in atmospheres],
                                                {"units": "W m-2 sr-1 m-1",
                                                 "long_name": f"path radiance observer -> target, mean over "
                                                              f"{lo:g}-{hi:g} um"})
    ds.attrs = {}  # the first frame's own source and notes are not the track's
    ds.attrs.update(cf_attributes("mitsuba-ir engagement track: LOWTRAN7 for every frame's path"))
    ds.attrs["trajectory"] = source
    ds.attrs["atmosphere_sources"] = " | ".join(dict.fromkeys(a.source for a in atmospheres))
    return ds


def write(geometry, atmospheres: list, path: Path, source: str = "") -> Path:
    """Write :func:`to_dataset` atomically as netCDF; every value finite (checked).

    Parameters
    ----------
    geometry : EngagementGeometry
        The frames' geometry.
    atmospheres : list of Atmosphere
        One per frame.
    path : Path
        The netCDF file.
    source : str
        The trajectory's description.

    Returns
    -------
    Path
        ``path``.
    """
    return write_netcdf(to_dataset(geometry, atmospheres, source), path, "the engagement's track as netCDF")
