"""The atmosphere of every frame of a moving engagement, and the engagement's track as a CF-1.10 netCDF.

:func:`frame_atmospheres` runs LOWTRAN7 for each frame's own lines of sight (:func:`mitsuba_ir.io.lowtran7.engagement`
with the frame's observer and target altitudes and range: the refracted ray that reaches the target, its
line-of-sight azimuth for the sun's scattering): direct runs, no interpolation. What arrives at the target whatever
the line of sight (the sky from each zenith angle, the direct sun: most of a sunlit frame's runs) depends on the
target's altitude alone: :class:`SkyGrid` runs it on a grid of altitudes and interpolates, checking each interval
against a run at its midpoint (within :data:`SKY_TOLERANCE`, else halved, else run at the frame's altitude).
Frames with the same path share their runs (LOWTRAN's run cache is keyed by the card deck: a still engagement runs
once) (measured in ``docs/moving.md``).

:func:`to_dataset` stacks the frames' atmospheres (:func:`mitsuba_ir.io.atmosphere_nc.to_dataset`) on a ``time``
dimension, with the engagement's geometry per frame as coordinates on ``time`` (``range_m``, ``elevation_deg``,
``aspect_deg``, ``los_azimuth_deg``, the altitudes, the rates, the sun's angles) and the band means of the
transmittance and the target path's radiance per band.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mitsuba_ir.config.scenario import BANDS, DEFAULT, Scenario
from mitsuba_ir.io.atmosphere_nc import to_dataset as atmosphere_dataset
from mitsuba_ir.io.files import write_netcdf
from mitsuba_ir.io.lowtran7 import cached_run, engagement
from mitsuba_ir.io.optional import require
from mitsuba_ir.io.provenance import cf_attributes
from mitsuba_ir.physics.atmosphere import sky_at_target

#: the sky at the target (the radiance arriving from each zenith angle, the direct sun) is run on a grid of altitudes
#: SKY_STEP_M apart and interpolated linearly between two nodes where the interval's midpoint, run as well, is
#: within SKY_TOLERANCE of the interpolation in every spectral bin's mean (each band in SKY_CHECK_BINS bins; each
#: zenith angle's radiance, the direct sun); an interval that is not is halved, down to SKY_MIN_STEP_M, below which
#: the frame's altitude is run itself. (Measured on the thesis' atmosphere, noon sun and none, 13 altitudes
#: 0.6-13.2 km, band means: 100 m steps miss by at most 0.35 %, 250 m steps by 2.3 % at 11.9 km, where the
#: horizontal sky changes fastest; a band-mean check let 16-bin means miss by 1.5 %.)
SKY_STEP_M = 200.0
SKY_MIN_STEP_M = 25.0
SKY_TOLERANCE = 0.005


class SkyGrid:
    """The sky at the target on an altitude grid (see :data:`SKY_STEP_M`): :meth:`at` an altitude, each node and
    midpoint run once (LOWTRAN's runs through ``cache``)."""

    def __init__(self, scenario: Scenario, sun, cache: Path | None = None, step_m: float = SKY_STEP_M):
        self.scenario, self.sun, self.cache, self.step_m = scenario, sun, cache, float(step_m)
        self._runs, self._checked, self._weights = {}, {}, {}
        self.worst = 0.0  # the largest midpoint miss of an interval used [1]

    def run(self, altitude_m: float) -> dict:
        """:func:`~mitsuba_ir.physics.atmosphere.sky_at_target` at ``altitude_m`` [m] (once per altitude).

        Parameters
        ----------
        altitude_m : float
            [m].

        Returns
        -------
        dict
        """
        k = round(float(altitude_m), 4)
        if k not in self._runs:
            sc = self.scenario
            self._runs[k] = sky_at_target(k, sc.model_atmosphere, sc.aerosol, sc.visibility_m, self.sun,
                                          run=lambda d: cached_run(d, self.cache))
        return self._runs[k]

    def _miss(self, a: float, b: float) -> float:
        """The interval's midpoint: the largest relative miss of the interpolation in a band mean (inf where the
        sun shines at one end and not at the other)."""
        if (a, b) not in self._checked:
            sa, sb, sm = self.run(a), self.run(b), self.run(0.5 * (a + b))
            lit = [x["solar_irradiance"] is not None for x in (sa, sb, sm)]
            if len(set(lit)) > 1:
                self._checked[a, b] = math.inf
            else:
                lam = sm["wavelength_m"]
                key = (len(lam), float(lam[0]), float(lam[-1]))
                if key not in self._weights:  # every run of one grid has LOWTRAN's one wavelength grid
                    self._weights[key] = _bin_means(lam)
                W = self._weights[key]
                keys = ("incident", "solar_irradiance") if lit[0] else ("incident",)
                worst = 0.0
                for k in keys:
                    mid = W @ (0.5 * (np.atleast_2d(sa[k]) + np.atleast_2d(sb[k]))).T
                    ref = W @ np.atleast_2d(sm[k]).T
                    ok = ref > 0
                    worst = max(worst, float(np.max(np.abs(mid - ref)[ok] / ref[ok])) if ok.any() else 0.0)
                self._checked[a, b] = worst
        return self._checked[a, b]

    def at(self, altitude_m: float) -> dict:
        """The sky at ``altitude_m`` [m]: interpolated between the nodes around it, or run there (see the class).

        Parameters
        ----------
        altitude_m : float
            [m].

        Returns
        -------
        dict
            As :func:`~mitsuba_ir.physics.atmosphere.sky_at_target`, with ``notes``.
        """
        h = float(altitude_m)
        step = self.step_m
        a = math.floor(h / step) * step
        while True:
            b = a + step
            if a <= 0.0 or h == a:
                break
            miss = self._miss(a, b)
            if miss <= SKY_TOLERANCE:
                self.worst = max(self.worst, miss)
                sa, sb, w = self.run(a), self.run(b), (h - a) / step
                out = {k: (1 - w) * np.asarray(sa[k]) + w * np.asarray(sb[k])
                       for k in ("incident", "solar_incident")}
                out["solar_irradiance"] = None if sa["solar_irradiance"] is None else \
                    (1 - w) * sa["solar_irradiance"] + w * sb["solar_irradiance"]
                out["keys"] = [*sa["keys"], *sb["keys"]]
                out["notes"] = (f"sky at the target: linear between LOWTRAN runs at {a:g} and {b:g} m (the "
                                f"midpoint's run within {miss:.2%} in every band mean)",)
                return out
            if step / 2 < SKY_MIN_STEP_M:
                break
            step /= 2
            a = math.floor(h / step) * step
        return self.run(h) | {"notes": ()}


#: the spectral bins the sky grid's check averages over: each band cut in this many (the default render's bins)
SKY_CHECK_BINS = 16


def _bin_means(lam) -> np.ndarray:
    """(bins, wavelengths) weights: row j times spectral values on ``lam`` is their mean over bin j (each band cut
    in :data:`SKY_CHECK_BINS`, 101 points a bin, linear interpolation as np.interp)."""
    rows = []
    eye = np.eye(len(lam))
    for band in BANDS.values():
        edges = np.linspace(band.lo_m, band.hi_m, SKY_CHECK_BINS + 1)
        for lo, hi in zip(edges[:-1], edges[1:]):
            x = np.linspace(lo, hi, 101)
            rows.append(np.mean([np.interp(x, lam, e) for e in eye], axis=1))
    return np.array(rows)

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
                      progress=None, sky_grid: bool = True) -> list:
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
    sky_grid : bool
        The sky at the target from :class:`SkyGrid` (False: run at every frame's altitude).

    Returns
    -------
    list of Atmosphere
    """
    done = {}
    out = []
    grid = SkyGrid(scenario, sun, cache) if sky_grid else None
    for i in range(len(geometry)):
        k = _key(geometry, i)
        if k not in done:
            done[k] = engagement(cache, observer_altitude_m=k[0], target_altitude_m=k[1], range_m=k[2],
                                 los_azimuth_deg=k[3], model=scenario.model_atmosphere, aerosol=scenario.aerosol,
                                 visibility_m=scenario.visibility_m, sun=sun,
                                 sky=grid.at(k[1]) if grid is not None else None)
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
