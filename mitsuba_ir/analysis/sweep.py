"""Parameter sweeps on Dask: one task per scenario (render both bands + camera), results as one
xarray Dataset (netCDF or zarr) with SI coordinates.

Spec (YAML or a dict)::

    grid:                       # Scenario fields (SI), Cartesian product; names as in mitsuba_ir.config.scenario.Scenario
      target_distance_m: [10000, 15794, 25000]
      peak_temperature_k: [600, 800]
    base: {r0_m: 0.25}          # fixed Scenario overrides (optional)
    bands: [mwir, lwir]         # detector per band: InSb (MWIR), HgCdTe (LWIR), as in the thesis
    integration_times_s: [1.25e-4, 1.0e-3]
    render: {spp: 8, bins: 4, oversampling: 2}   # per-pass samples, wavelength bins, render px per FPA px
    seed: 0
    presets: {mwir: mwir_insb_14bit, lwir: lwir_mct_14bit}   # real cameras (optional); then the grid and base
                                # may also hold their readout fields (READOUT_FIELDS: prnu_percent, adc_bits, ...)

Each task regenerates the scene from its Scenario (:func:`mitsuba_ir.scene.builder.write_scene_files`: camera scale,
pixel footprint, spot and named points follow the swept geometry), renders each band
(:func:`mitsuba_ir.render.core.render_scene`), runs the camera (:func:`mitsuba_ir.camera.pipeline.run_camera`) at
each integration time and records the named pixels (hot spot, body, background; :mod:`mitsuba_ir.camera.pixels`).

* Deterministic: a task's seed is a hash of its parameters and of the spec's seed, and Mitsuba's LLVM renders
  are bitwise reproducible, so a distributed sweep equals the serial one bit for bit.
* Resumable: each finished task is cached as ``sweep_cache/<key>.json`` beside the output, shared by the sweeps there (atomic write) and never recomputed;
  an interrupted sweep resumes where it stopped. A task that fails records its error string in the Dataset
  (variable ``error``) and the sweep goes on.
* The atmosphere follows the engagement (``atmosphere: engagement``, the default): each task's scene gets the
  atmosphere of its own geometry and conditions from LOWTRAN7 (the ``engagement`` source of :mod:`mitsuba_ir.io.atmospheres`:
  its range, altitudes, elevation, aerosol, visibility, sun), each LOWTRAN run cached on disk by its card deck, so
  tasks of the same geometry (and Dask workers on one machine) share it. A swept ``target_distance_m`` moves the
  target at its altitude (the ground range follows; :meth:`Scenario.with_consistent_geometry`).
  ``atmosphere: fixed`` (or ``shipped``) keeps the shipped tables of the thesis' geometry for every task (the former behaviour:
  the path is 15.8 km at every range), for comparison; any other registered source
  (:mod:`mitsuba_ir.config.atmospheres`) gives each task its atmosphere the same way. The Dataset's ``atmosphere`` variable says which, per task.
* Real cameras (``presets``: a camera preset with an ADC and a NUC per band): each task's camera is the preset with
  the task's readout fields (a sweep over PRNU or ADC bits), and the Dataset gains per named pixel the NUC-corrected
  code ``dn``, the noise its codes' conversion back to electrons leaves ``noise_conversion`` (the residual fixed
  pattern, the calibration's noise, quantisation: :mod:`mitsuba_ir.camera.radiometric`) and the SNR with it,
  ``snr_real``.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
import math
import os
import shutil
import time
import warnings
from pathlib import Path

import numpy as np

from mitsuba_ir import __version__
from mitsuba_ir.camera.model import CameraModel, SaturationWarning
from mitsuba_ir.camera.pipeline import run_camera
from mitsuba_ir.camera.pixels import named_pixels
from mitsuba_ir.camera.radiometric import radiometric_calibration
from mitsuba_ir.config.atmospheres import canonical_atmosphere_source
from mitsuba_ir.config.readout import READOUT_FIELDS, preset, real_camera, with_readout_fields
from mitsuba_ir.config.scenario import BAND_DETECTOR as DETECTOR
from mitsuba_ir.config.scenario import DEFAULT, FIELD_UNITS, Scenario
from mitsuba_ir.config.scenario import check_values as check_scenario
from mitsuba_ir.io.atmospheres import atmosphere_for
from mitsuba_ir.io.files import read_yaml, write_text
from mitsuba_ir.io.optional import require
from mitsuba_ir.io.provenance import cf_attributes
from mitsuba_ir.kernel.runtime import set_threads
from mitsuba_ir.render.core import render_scene
from mitsuba_ir.scene.builder import DetecConfig, write_scene_files

PIXELS = ("hot spot", "body", "background")

NOISE = ("photon", "dark", "johnson", "transfer", "fat_zero", "ktc", "preamp", "total")


class SweepError(ValueError):
    """A bad sweep spec (one line naming the problem)."""


@dataclasses.dataclass(frozen=True)
class RenderSettings:
    """How each task renders: samples per pixel, wavelength bins, film oversampling (render pixels per FPA pixel)."""

    spp: int = 8
    bins: int = 4
    oversampling: int = 2


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A validated sweep (:func:`load_spec`): the ``grid`` {Scenario field: values} (SI, the field's units), the
    ``base`` values of other fields, the bands, the integration times [s], the render settings, the seed, and the
    ``atmosphere`` source as written (a name of :mod:`mitsuba_ir.config.atmospheres`)."""

    grid: dict
    base: dict
    bands: list
    integration_times_s: list
    render: RenderSettings
    seed: int
    atmosphere: str = "engagement"
    presets: dict | None = None



def _scenario_fields() -> dict:
    return {f.name: f for f in dataclasses.fields(Scenario) if f.type in ("float", "int", float, int)}


def load_spec(spec) -> SweepSpec:
    """Validate a spec (path to YAML, a dict, or a SweepSpec) and return it as a :class:`SweepSpec` (lists of
    floats, defaults filled).

    Parameters
    ----------
    spec : path-like, dict or SweepSpec
        The spec.

    Returns
    -------
    SweepSpec
    """
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, (str, Path)):
        spec = read_yaml(spec, "sweep spec", SweepError)
    if not isinstance(spec, dict):
        raise SweepError("sweep spec must be a mapping with 'grid' (and optionally base, bands, ...)")
    from pydantic import ValidationError  # lazy: pydantic loads only where it is used

    try:
        m = _spec_model().model_validate(spec)
    except ValidationError as exc:
        e = exc.errors()[0]
        where = ".".join(str(x) for x in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            top = "render" if e["loc"][0] == "render" else None
            model = _spec_model()
            valid = sorted((model.model_fields["render"].annotation if top else model).model_fields)
            msg = f"unknown key(s) {[e['loc'][-1]]}" + (f" in {top}" if top else "") + f"; valid: {valid}"
        elif not msg.startswith(("grid", "bands", "integration_times_s", "render", "'")):
            msg = f"{where}: {msg}, got {e.get('input')!r}"
        raise SweepError(f"sweep spec: {msg}") from None
    out = SweepSpec(m.grid, m.base, m.bands, m.integration_times_s, RenderSettings(**m.render.model_dump()), m.seed,
                    m.atmosphere, dict(m.presets) if m.presets is not None else None)
    _check_presets(out)
    check_values(out)
    return out


def _check_presets(spec: SweepSpec) -> None:
    """Real cameras: one registered preset with an ADC and a NUC per band, and readout fields only with them (one
    line naming the problem)."""
    readout = sorted(k for k in (*spec.grid, *spec.base) if k in READOUT_FIELDS)
    if spec.presets is None:
        if readout:
            raise SweepError(f"sweep spec: readout field(s) {', '.join(readout)} need presets (a real camera per band, "
                             "e.g. presets: {mwir: mwir_insb_14bit, lwir: lwir_mct_14bit})")
        return
    if set(spec.presets) != set(spec.bands):
        raise SweepError(f"sweep spec: presets must name one camera per band {spec.bands}, got {sorted(spec.presets)}")
    for band, name in spec.presets.items():
        try:
            real_camera(name)
        except ValueError as exc:
            raise SweepError(f"sweep spec: presets {band}: {exc}") from None


#: the most tasks one sweep may have (a bigger grid is refused at once: split it, or coarsen a dimension)
MAX_TASKS = 10_000


def check_values(spec: SweepSpec) -> None:
    """Every task's scenario is a possible one, checked before any cluster starts: the grid's size (at most
    :data:`MAX_TASKS`), each value's range (:func:`mitsuba_ir.config.scenario.check_values`: finite, > 0 for a length,
    reflectivities within [0, 1] ...) and the engagement's geometry (a slant range that reaches the target).

    Parameters
    ----------
    spec : SweepSpec
        The spec.
    """
    n = math.prod(len(v) for v in spec.grid.values())
    if n > MAX_TASKS:
        sizes = " x ".join(f"{len(v)} {k}" for k, v in spec.grid.items())
        raise SweepError(f"sweep spec: grid of {n} tasks ({sizes}) is more than {MAX_TASKS}; split it into several "
                         "sweeps or use fewer values")
    for name, v in _split(spec.base)[0].items():
        try:
            check_scenario({name: v})
        except ValueError as exc:
            raise SweepError(f"sweep spec: base {exc}") from None
    for params in tasks(spec):
        values, readout = _split({**spec.base, **params})
        try:
            check_scenario(values)
            dataclasses.replace(DEFAULT, **{k: _cast(k, v) for k, v in values.items()}).with_consistent_geometry(values)
            for band in spec.presets or {}:
                _task_readout(spec, band, readout)
        except ValueError as exc:
            where = ", ".join(f"{k}={v:g}" for k, v in params.items())
            raise SweepError(f"sweep spec: grid point ({where}): {exc}") from None


def _known_names(d: dict) -> dict:
    """``d`` if each of its keys is a numeric Scenario field or a readout field, else ValueError naming the valid ones."""
    fields = _scenario_fields()
    for name in d:
        if name not in fields and name not in READOUT_FIELDS:
            raise ValueError(f"{name!r} is not a numeric Scenario field; valid: {', '.join(sorted(fields))}; "
                             f"with presets, also the readout fields {', '.join(READOUT_FIELDS)}")
    return d


@functools.lru_cache(maxsize=1)
def _spec_model():
    # size: the model's classes and validators in one place, built on first use (pydantic imported lazily)
    """The sweep spec as a pydantic model: unknown keys refused, numbers finite, names Scenario fields."""

    # lazy: pydantic loads only where it is used
    from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr, field_validator

    _names = _known_names

    class RenderSpec(BaseModel):
        model_config = ConfigDict(extra="forbid")
        spp: StrictInt = Field(8, ge=1)
        bins: StrictInt = Field(4, ge=1)
        oversampling: StrictInt = Field(2, ge=1)

    class SweepSpec(BaseModel):
        model_config = ConfigDict(extra="forbid")
        grid: dict[str, list[float]]
        base: dict[str, float] = {}
        bands: list[str] = ["mwir", "lwir"]
        integration_times_s: list[float] = [1.25e-4, 1e-3]
        render: RenderSpec = RenderSpec()
        seed: StrictInt = 0
        atmosphere: StrictStr = "engagement"  # a registered source (mitsuba_ir.config.atmospheres), as written
        presets: dict[str, StrictStr] | None = None  # band -> a real camera's preset

        @field_validator("atmosphere")
        @classmethod
        def _atmosphere(cls, v):
            canonical_atmosphere_source(v)  # ValueError naming the registered sources
            return v

        @field_validator("grid", mode="before")
        @classmethod
        def _grid_lists(cls, v):
            if not isinstance(v, dict) or not v:
                raise ValueError("grid must map at least one Scenario field to a list of values")
            return {k: (x if isinstance(x, (list, tuple)) else [x]) for k, x in v.items()}

        @field_validator("grid")
        @classmethod
        def _grid_values(cls, v):
            for name, vals in _names(v).items():
                if not vals or not all(math.isfinite(x) for x in vals):
                    raise ValueError(f"grid {name} must be a non-empty list of finite numbers, got {vals!r}")
                if len(set(vals)) != len(vals):
                    raise ValueError(f"grid {name} repeats a value: {vals!r}")
            return v

        @field_validator("base")
        @classmethod
        def _base(cls, v):
            return _names(v)

        @field_validator("bands", mode="before")
        @classmethod
        def _bands(cls, v):
            if isinstance(v, str):
                v = [v]
            if not isinstance(v, list) or not v or any(b not in DETECTOR for b in v):
                raise ValueError(f"bands must be a list of {sorted(DETECTOR)}, got {v!r}")
            if len(set(v)) != len(v):
                raise ValueError(f"bands repeats a band: {v!r}")
            return v

        @field_validator("integration_times_s")
        @classmethod
        def _taus(cls, v):
            if not v or not all(math.isfinite(t) and t > 0 for t in v):
                raise ValueError(f"integration_times_s must be finite and > 0 s, got {v!r}")
            if len(set(v)) != len(v):
                raise ValueError(f"integration_times_s repeats a value: {v!r}")
            return v

    return SweepSpec


def tasks(spec: SweepSpec) -> list[dict]:
    """The grid points, in C order of the grid's dimensions.

    Parameters
    ----------
    spec : SweepSpec
        The spec.

    Returns
    -------
    list of dict
    """
    names = list(spec.grid)
    return [dict(zip(names, vals)) for vals in itertools.product(*(spec.grid[n] for n in names))]


def task_key(params: dict, spec: SweepSpec) -> str:
    """Content hash of everything a task's result depends on (its cache file name).

    Parameters
    ----------
    params : dict
        The grid point.
    spec : SweepSpec
        The spec.

    Returns
    -------
    str
    """
    what = {"params": params, "base": spec.base, "bands": spec.bands, "render": dataclasses.asdict(spec.render),
            "taus": spec.integration_times_s, "seed": spec.seed, "version": __version__, "atmosphere": spec.atmosphere}
    if spec.presets is not None:  # (absent otherwise: the ideal cameras' keys as before)
        what["presets"] = spec.presets
    blob = json.dumps(what, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def task_seed(key: str) -> int:
    """The camera noise's seed of a task, from its key (reproducible, different per task).

    Parameters
    ----------
    key : str
        :func:`task_key`.

    Returns
    -------
    int
    """
    return int(key[:5], 16)  # 20 bits: render_scene takes seeds < 4e6 (Mitsuba seeds are 32-bit, x 1000 per launch)


def run_task(params: dict, spec: SweepSpec, cache_dir: str, threads: int | None = None) -> dict:
    """Render + camera for one grid point; cached in ``cache_dir/<key>.json``.  Never raises: a failure returns
    ``{"error": "..."}``, not cached (the next run tries the task again).

    Parameters
    ----------
    params : dict
        The grid point.
    spec : SweepSpec
        The spec.
    cache_dir : str
        The task cache.
    threads : int, optional
        Dr.Jit threads.

    Returns
    -------
    dict
        SNR [1], signal and noise [e-], or ``error``.
    """
    key = task_key(params, spec)
    cache = Path(cache_dir) / f"{key}.json"
    if (hit := read_cached(cache)) is not None:
        return hit
    t0 = time.perf_counter()
    work = Path(cache_dir) / f"{key}.work"
    try:
        if threads:
            set_threads(threads)

        sc, atm = _task_scene(params, spec, work)
        readout = _split({**spec.base, **params})[1]
        out = {"params": params, "key": key, "bands": {},
               "atmosphere": atm.source.split(" [runs")[0] if atm is not None else "shipped tables (thesis geometry)"}
        r = spec.render
        for band in spec.bands:
            img = render_scene(work / f"detec_{band}.xml", None, None, spp=r.spp, bins=r.bins,
                               seed=task_seed(key)).image
            out["bands"][band] = _camera_rows(img, band, spec, sc, task_seed(key), readout)
        out["seconds"] = time.perf_counter() - t0
        bad = [k for k, v in _flat_numbers(out) if not math.isfinite(v)]
        if bad:
            raise ValueError(f"non-finite result(s) {bad[:3]}")
    except Exception as exc:  # recorded in the Dataset; the sweep goes on
        # a failure is not a result: not cached, so the next run tries the task again
        out = {"params": params, "key": key, "error": f"{type(exc).__name__}: {exc}".splitlines()[0][:500]}
        return out
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return _cache_result(cache, out)


def _task_scene(params: dict, spec: SweepSpec, work: Path):
    """(scenario, atmosphere) of a task, its DETEC scenes written into ``work``: the spec's base values and the task's
    parameters on the default scenario (geometry made consistent), the atmosphere from the spec's source (None: the
    shipped tables, which the scene names; any other source's tables are written beside the scene)."""
    values = _split({**spec.base, **params})[0]
    sc = dataclasses.replace(DEFAULT, **{k: _cast(k, v) for k, v in values.items()}).with_consistent_geometry(values)
    r = spec.render
    source = canonical_atmosphere_source(spec.atmosphere)
    atm = None if source == "shipped" else atmosphere_for(source, sc)
    write_scene_files(work, DetecConfig(scenario=sc, oversampling=r.oversampling, spp=r.spp, atmosphere=atm,
                                        los_azimuth_deg=sc.los_azimuth_deg))
    return sc, atm


def _split(values: dict) -> tuple:
    """(Scenario fields, readout fields) of a task's values."""
    return ({k: v for k, v in values.items() if k not in READOUT_FIELDS},
            {k: v for k, v in values.items() if k in READOUT_FIELDS})


def _task_readout(spec: SweepSpec, band: str, readout: dict):
    """(the band's preset, its readout with the task's readout fields): ValueError naming a bad value."""
    p = preset(spec.presets[band])
    return p, with_readout_fields(p.readout, readout)


def _camera_rows(img, band: str, spec: SweepSpec, sc, seed: int, readout: dict | None = None) -> list:
    # size: one band's render, the spec, the task's scenario, seed and readout fields
    """Per integration time of the spec: the named pixels' SNR, signal, noise terms and saturation of one band's
    render through the camera; with a real camera (``spec.presets``) also its NUC-corrected code, the noise of its
    codes' conversion back to electrons and the SNR with it."""
    real = None
    if spec.presets is not None:
        p, ro = _task_readout(spec, band, readout or {})
        real = (ro, dataclasses.replace(sc, **{k: v for k, v in p.scenario.items()
                                             if k not in spec.base and k not in spec.grid}))
    per_tau = []
    for tau in spec.integration_times_s:
        with warnings.catch_warnings():  # saturation is recorded per pixel in the Dataset instead
            warnings.simplefilter("ignore", SaturationWarning)
            if real is None:
                cam = run_camera(img, DETECTOR[band], tau, scenario=sc, seed=seed)
            else:
                cam = run_camera(img, DETECTOR[band], tau, scenario=real[1], seed=seed, readout=real[0],
                                 output_level="dn")
                conv = np.sqrt(_conversion_variance(img, band, tau, real, cam, seed))
        pix = named_pixels(img, cam.header.alignment, scenario=sc)
        row = {}
        for name in PIXELS:
            rr, cc = pix[name].rc
            row[name] = {"snr": float(cam.snr[rr, cc]), "signal_e": float(cam.signal_e[rr, cc]),
                         **{f"noise_{k}": float(cam.noise[k][rr, cc]) for k in NOISE},
                         "saturated": bool(cam.saturated[rr, cc])}
            if real is not None:
                n_real = math.hypot(float(cam.noise["total"][rr, cc]), float(conv[rr, cc]))
                row[name].update(dn=float(cam.dn[rr, cc]), noise_conversion=float(conv[rr, cc]),
                                 snr_real=float(cam.signal_e[rr, cc]) / n_real)
        per_tau.append(row)
    return per_tau


def _conversion_variance(img, band: str, tau: float, real: tuple, cam, seed: int) -> np.ndarray:
    """The variance a real camera's codes' conversion back to electrons leaves at each pixel's signal [e-^2]
    (:meth:`~mitsuba_ir.camera.radiometric.RadiometricCalibration.variance_e2`)."""
    model = CameraModel.for_image(img, DETECTOR[band], tau, real[1], readout=real[0])
    rc = radiometric_calibration(model, img.header.band_m, cam.nuc, cam.dn.shape, seed, cam.fixed_pattern)
    return rc.variance_e2(np.maximum(cam.signal_e, 0.0))


def _cache_result(cache: Path, out: dict) -> dict:
    """Write a finished task's result to its cache file; a read-only cache: the result still counts (a warning),
    the next run recomputes it."""
    try:
        write_text(cache, json.dumps(out, allow_nan=False))
    except OSError as exc:
        warnings.warn(f"sweep cache {cache.parent} is not writable ({exc.strerror}): task {out['key']} not cached",
                      stacklevel=2)
    return out


def read_cached(path: Path) -> dict | None:
    """A finished task's cached result, or None: absent, a recorded failure (an old cache's: retried), or unreadable
    -- a truncated or corrupt entry is named in a warning and removed, so that the task runs again and replaces it.

    Parameters
    ----------
    path : Path
        A cache entry.

    Returns
    -------
    dict or None
    """
    path = Path(path)
    if not path.is_file():
        return None
    try:
        r = json.loads(path.read_text())
        if not isinstance(r, dict) or ("error" not in r and "bands" not in r):
            raise ValueError("not a task result")
    except (OSError, ValueError) as exc:
        warnings.warn(f"sweep cache entry {path} is unreadable ({str(exc).splitlines()[0]}): recomputing it",
                      stacklevel=2)
        try:
            path.unlink()
        except OSError:
            pass
        return None
    return None if "error" in r else r


def _cast(name, v):
    f = _scenario_fields()[name]
    return int(round(v)) if f.type in ("int", int) else float(v)


def _flat_numbers(d, prefix=""):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _flat_numbers(v, f"{prefix}{k}.")
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _flat_numbers(v, f"{prefix}{i}.")
    elif isinstance(d, float):
        yield prefix[:-1], d


def to_dataset(spec: SweepSpec, results: list[dict]):
    """xarray Dataset: dims (grid..., band, integration_time, pixel); SNR, signal, the noise terms, a saturation
    flag, and per task the error string ('' when it succeeded) and run time.

    Parameters
    ----------
    spec : SweepSpec
        The spec.
    results : list of dict
        The tasks' results.

    Returns
    -------
    xarray.Dataset
    """
    xr = require("xarray", "a sweep's Dataset")

    names = list(spec.grid)
    shape = tuple(len(spec.grid[n]) for n in names)
    nb, nt, npx = len(spec.bands), len(spec.integration_times_s), len(PIXELS)
    by_key = {r["key"]: r for r in results}
    fields = ["snr", "signal_e", *[f"noise_{k}" for k in NOISE]] + (["dn", "noise_conversion", "snr_real"]
                                                                    if spec.presets is not None else [])
    arrs = {f: np.full(shape + (nb, nt, npx), np.nan) for f in fields}
    sat = np.zeros(shape + (nb, nt, npx), np.int8)
    err = np.full(shape, "", dtype=object)
    atm = np.full(shape, "", dtype=object)
    secs = np.full(shape, np.nan)
    for idx in itertools.product(*(range(s) for s in shape)):
        params = {n: spec.grid[n][i] for n, i in zip(names, idx)}
        r = by_key.get(task_key(params, spec))
        if r is None:
            err[idx] = "not run"
            continue
        if "error" in r:
            err[idx] = r["error"]
            continue
        secs[idx] = r["seconds"]
        atm[idx] = r.get("atmosphere", "")
        for ib, band in enumerate(spec.bands):
            for it in range(nt):
                for ip, p in enumerate(PIXELS):
                    v = r["bands"][band][it][p]
                    for f in fields:
                        arrs[f][idx + (ib, it, ip)] = v[f]
                    sat[idx + (ib, it, ip)] = int(v["saturated"])
    dims = (*names, "band", "integration_time", "pixel")
    units = {"snr": "1", "signal_e": "count", **{f"noise_{k}": "count" for k in NOISE}, "dn": "1",
             "noise_conversion": "count", "snr_real": "1"}
    long = {"snr": "signal-to-noise ratio S / N_total (eq. 3.38)", "signal_e": "photo-electrons per FPA pixel",
            **{f"noise_{k}": f"{k.replace('_', ' ')} noise (rms)" for k in NOISE},
            "dn": "the real camera's code after its NUC (digital numbers)",
            "noise_conversion": "noise the codes' conversion back to electrons leaves (residual fixed pattern, "
                                "calibration noise, quantisation; rms electrons)",
            "snr_real": "signal-to-noise ratio with the conversion's noise"}
    data = {f: (dims, arrs[f], {"units": units[f], "long_name": long[f]}) for f in fields}
    data["saturated"] = (dims, sat, {"units": "1", "long_name": "mean charge reaches the full well (1) or not (0)"})
    data["error"] = (tuple(names), err.astype(str), {"long_name": "task error ('' = succeeded)"})
    data["task_seconds"] = (tuple(names), secs, {"units": "s", "long_name": "task wall time"})
    data["atmosphere"] = (tuple(names), atm.astype(str), {"long_name": "the task's atmosphere (LOWTRAN7 inputs)"})
    coords = {n: (n, np.asarray(spec.grid[n]), {"units": {**FIELD_UNITS, **READOUT_FIELDS}[n][0],
                                                 "long_name": {**FIELD_UNITS, **READOUT_FIELDS}[n][1]})
              for n in names}
    coords["band"] = ("band", np.asarray(spec.bands), {"long_name": "spectral band (MWIR: InSb, LWIR: HgCdTe)"})
    coords["integration_time"] = ("integration_time", np.asarray(spec.integration_times_s),
                                  {"units": "s", "long_name": "integration time"})
    coords["pixel"] = ("pixel", np.asarray(PIXELS), {"long_name": "named FPA pixel (mitsuba_ir.camera.pixels)"})

    attrs = {**cf_attributes("mitsuba-ir parameter sweep"), "spec": json.dumps(dataclasses.asdict(spec), sort_keys=True),
             "comment": "SI units; radiance per nm inside spectral EXRs, per m in the Python API"}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def cache_dir(out: Path) -> Path:
    """The task cache of a sweep writing ``out``: ``sweep_cache/`` in its folder, shared by every sweep there (a task's
    file is named by its key, :func:`task_key`, which covers everything that changes its result).

    Parameters
    ----------
    out : Path
        The result's path.

    Returns
    -------
    Path
    """
    return Path(out).parent / "sweep_cache"


def run_sweep(spec, out: Path, scheduler: str | None = None, workers: int | None = None, progress=None,
              client=None, dashboard=None):
    """Run (or resume) a sweep whose result will be ``out`` (its task cache beside it, :func:`cache_dir`); returns
    the Dataset, which :func:`mitsuba_ir.report.sweep.write_dataset` writes.

    ``client``: an existing dask.distributed Client; else ``scheduler`` (address of a running scheduler) or a
    LocalCluster with ``workers`` processes (default: one per two cores, >= 1). ``progress(done, total, text)``;
    ``dashboard(link)``: called with the Dask dashboard's address once the cluster runs.  Finished tasks are
    taken from :func:`cache_dir` (shared across outputs: the same task under another output name is not redone).

    Parameters
    ----------
    spec : path-like, dict or SweepSpec
        The spec.
    out : Path
        The result.
    scheduler : str, optional
        Dask's scheduler.
    workers : int, optional
        Workers [1].
    progress : callable, optional
        ``progress(advance, description)``.
    client : distributed.Client, optional
        A Dask client.
    dashboard : str, optional
        The dashboard's address.

    Returns
    -------
    xarray.Dataset
    """
    dd = require("dask.distributed", "mitsuba-ir sweep")
    Client, LocalCluster, as_completed = dd.Client, dd.LocalCluster, dd.as_completed

    spec = load_spec(spec)
    out = Path(out)
    cache = cache_dir(out)
    try:
        cache.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepError(f"sweep cache {cache} cannot be made ({exc.strerror})") from None
    todo = tasks(spec)
    results, pending = [], []
    for p in todo:
        hit = read_cached(cache / f"{task_key(p, spec)}.json")
        (results.append(hit) if hit is not None else pending.append(p))
    if progress:
        progress(len(results), len(todo), f"{len(results)} cached")
    own = None
    if pending:
        if client is None:
            client = own = _client(Client, LocalCluster, scheduler, workers)
        if dashboard is not None and getattr(client, "dashboard_link", None):
            dashboard(client.dashboard_link)
        nworkers = max(1, len(client.scheduler_info().get("workers", {})) or 1)
        threads = max(1, (os.cpu_count() or 2) // nworkers) if not scheduler else None
        try:
            futs = [client.submit(run_task, p, spec, str(cache), threads, key=f"mitsuba-ir-{task_key(p, spec)}",
                                  pure=False) for p in pending]
            for fut in as_completed(futs):
                r = fut.result()
                results.append(r)
                if progress:
                    progress(len(results), len(todo), "error" if "error" in r else "done")
        finally:
            if own is not None:
                cluster = getattr(own, "cluster", None)
                own.close()
                if cluster is not None:
                    cluster.close()
    ds = to_dataset(spec, results)
    return ds


def _client(Client, LocalCluster, scheduler, workers):
    """A Client of the scheduler at ``scheduler`` (one line if none answers there in 10 s), or of a LocalCluster of
    ``workers`` processes (default: one per two cores)."""
    if scheduler:
        try:
            return Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise SweepError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler there "
                             f"({str(exc).splitlines()[0][:200]})") from None
    n = workers or max(1, (os.cpu_count() or 2) // 2)
    return Client(LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0"))
