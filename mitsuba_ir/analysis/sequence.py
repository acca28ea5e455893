"""Frame sequences of a laser-heated target: the heating model's T(x, t) through the renderer's fixed geometry and the
camera, frame by frame, with independent seeded noise.

While only the temperature changes, the geometry does not: each band is rendered once (the skin at the start
temperature, :func:`mitsuba_ir.scene.builder.write_scene_files` with a ``temperature_map`` skin), and every frame
is the retrieval's fixed-geometry forward map (:mod:`mitsuba_ir.analysis.forward`: the render's sub-pixel hits,
their Kirchhoff emissivity and the tau-weighted band Planck table; the camera's chain on a window of FPA pixels)::

    S(t) = S_const + O[E(T(x_hits, t))] + S_refl                          [e-, FPA window]

(background and path radiance, the target's emission at the frame's temperatures, the reflected environment and
sun). A subset of frames (``check_frames``) is also rendered in full with that frame's texture and put through the
camera; :func:`run_sequence` records both and their difference against the renders' own Monte Carlo error
(:data:`CHECK_SEEDS` renders of the frame with different seeds: the standard error of their mean, with the one
render's own error, which the fast path inherits, added in quadrature).

Units: SI (m, s, K); signals in photo-electrons per FPA pixel.
"""
from __future__ import annotations

import dataclasses
import functools
import math
import time
import warnings
from pathlib import Path
from typing import Literal

import numpy as np
from scipy.optimize import minimize_scalar

from mitsuba_ir.analysis.forward import (
    CameraOperator,
    TargetGeometry,
    operator_window,
    reflected_on_crop,
    window_slices,
)
from mitsuba_ir.analysis.heat import resolved, run_heat
from mitsuba_ir.analysis.retrieval import BandModel, fit_thesis
from mitsuba_ir.analysis.sequence_estimates import ESTIMATE_METHODS, FrameEstimates, estimate_frames
from mitsuba_ir.analysis.sequence_geometry import (
    GEOMETRY_TOLERANCE_DEG,
    GEOMETRY_TOLERANCE_PX,
    MAX_GEOMETRY_BLOCKS,
    GeometryBlocks,
    block_scenario,
    engagement_geometry,
    frame_coordinates,
    geometry_blocks,
    los_rate_fpa,
    smear_px,
    spec_trajectory,
    tracking_offsets,
)
from mitsuba_ir.camera import temporal
from mitsuba_ir.camera.display import AGC_MODES
from mitsuba_ir.camera.model import SaturationWarning
from mitsuba_ir.camera.noise import NOISE_NAMES
from mitsuba_ir.camera.nuc import calibrated, replace_bad_pixels
from mitsuba_ir.camera.pipeline import fpa_layout, run_camera
from mitsuba_ir.camera.radiometric import radiometric_calibration
from mitsuba_ir.config.atmospheres import canonical_atmosphere_source
from mitsuba_ir.config.heating import HEAT_DEFAULTS as HEAT
from mitsuba_ir.config.heating import HeatSpec
from mitsuba_ir.config.motion import Motion
from mitsuba_ir.config.readout import READOUT_FIELDS, preset, real_camera, with_readout_fields
from mitsuba_ir.config.scenario import BAND_DETECTOR, CAMERA_INTEGRATION_TIME_S, DEFAULT
from mitsuba_ir.io.atmospheres import atmosphere_for
from mitsuba_ir.io.files import read_yaml
from mitsuba_ir.io.jitter_psd import read_jitter_psd
from mitsuba_ir.physics import heating as H
from mitsuba_ir.physics import mesh_uv as UV
from mitsuba_ir.physics.heating import MATERIALS
from mitsuba_ir.render.core import render_scene
from mitsuba_ir.scene.builder import DetecConfig, write_scene_files

#: full renders per checked frame (different seeds) and their samples per pixel per pass relative to the sequence's
CHECK_SEEDS, CHECK_SPP_FACTOR = 3, 4


@dataclasses.dataclass
class BandFrames:
    """One band's frames on its FPA window: the mean ``signal`` and its total ``noise`` (n, h, w) [e-, e- rms], the
    noisy ``frame`` [e-] (the camera's, clipped at the full well; a real array's: its codes converted back to
    electrons, plus the dark charge), the dark charge ``dark_e`` [e-] in each, and the ``saturated`` pixels
    (n, h, w)."""

    signal: np.ndarray
    noise: np.ndarray
    frame: np.ndarray
    dark_e: float
    saturated: np.ndarray
    # a real array's (spec.presets): the variance its codes' conversion leaves (n, h, w) [e-^2] (in ``noise``
    # already) and the pixels it trusts (h, w); None for the ideal array
    conversion_var: np.ndarray | None = None
    good: np.ndarray | None = None


@dataclasses.dataclass
class ThesisTrack:
    """The thesis' two-band estimator (eq. 4.4, case 3) on every noisy frame at one FPA pixel (``row``, ``col``,
    0-based): ``t_eff_k`` [K] and ``eps`` per frame."""

    row: int
    col: int
    t_eff_k: np.ndarray
    eps: np.ndarray


@dataclasses.dataclass
class BandSetup:
    """One band's render and its fixed geometry: the render ``img``, the target geometry ``g``, the camera operator
    ``op``, the target's fixed radiance above the background ``f0``, the constant and reflected signals, the scene
    ``xml``; ``fast``: the fast frames' texture lookup (set when the frames are made); ``refl``: the reflected part
    of ``f0`` on the crop (the registered retrieval moves it with the frame)."""

    img: object
    g: object
    op: object
    f0: np.ndarray
    s_const: np.ndarray
    s_refl: np.ndarray
    xml: Path
    fast: dict | None = None
    refl: np.ndarray | None = None  # the reflected environment and sun on the crop [W m-2 sr-1 nm-1] (in f0)


@dataclasses.dataclass
class SequenceResult:
    """A sequence (:func:`run_sequence`): the frame times [s] and the true peak temperature [K] at each, each band's
    frames (:class:`BandFrames`) and set-up (:class:`BandSetup`), the full-render checks (one row each), the thesis'
    estimator's track, the per-frame retrievals (``estimates``:
    :func:`mitsuba_ir.analysis.sequence_estimates.estimate_frames`), the line-of-sight shifts [FPA px] (None without
    jitter), the heating run, the CPU seconds of each stage; ``files``: what
    :func:`mitsuba_ir.report.sequence.write_all` wrote."""

    times_s: np.ndarray
    peak_temperature_k: np.ndarray
    frames: dict
    bands: dict
    checks: list
    cpu_s: dict
    heat: object
    segments: int
    integration_time_s: float
    los_shift_px: np.ndarray | None = None
    thesis: ThesisTrack | None = None
    estimates: FrameEstimates | None = None
    files: list = dataclasses.field(default_factory=list)
    # a moving sequence's (spec.trajectory): each frame's engagement, the geometry blocks and each block's set-ups
    # ({band: BandSetup}; ``bands`` is the first block's); None and [bands] when still
    geometry: object = None
    blocks: GeometryBlocks | None = None
    block_bands: list = dataclasses.field(default_factory=list)
    # each frame's engagement (sequence_geometry.FRAME_COORDS: range, elevation, aspect, ...), still or moving
    frame_geometry: dict = dataclasses.field(default_factory=dict)

    @property
    def block_of(self) -> np.ndarray:
        """Each frame's geometry block (zeros when still)."""
        return _block_of(self.blocks, len(self.times_s))


def _block_of(blocks, n: int) -> np.ndarray:
    """Each of ``n`` frames' geometry block (zeros when still: one block)."""
    return np.zeros(n, int) if blocks is None else np.asarray(blocks.block)


@dataclasses.dataclass(frozen=True)
class SequenceSpec:
    """A sequence: the laser and skin (``mitsuba_ir.physics.heating``), the frame times [s], the bands, the
    integration time [s], the render settings of the one render per band, the frames also rendered in full."""

    # the heating set-up: HeatSpec's fields and defaults (mitsuba_ir.config.heating, shared with mitsuba-ir heat)
    power_w: float = HEAT.power_w
    beam_radius_m: float = HEAT.beam_radius_m
    absorptivity: float | None = HEAT.absorptivity
    material: str = HEAT.material
    conductivity_w_m_k: float | None = HEAT.conductivity_w_m_k  # instead of the material's table value
    thickness_m: float = HEAT.thickness_m
    emissivity: float | None = HEAT.emissivity  # None: the scene's 1 - rho_spec - rho_diff
    h_w_m2_k: float = HEAT.h_w_m2_k
    jitter_m: float = HEAT.jitter_m
    dwell_s: float = HEAT.dwell_s
    dt_s: float = HEAT.dt_s
    spacing_m: float = HEAT.spacing_m
    length_m: float = HEAT.length_m
    frames: int = 100  # frame times: uniform over (0, dwell]
    bands: tuple = ("mwir", "lwir")
    integration_time_s: float = CAMERA_INTEGRATION_TIME_S
    spp: int = 4
    bins: int = 4
    oversampling: int = 2
    n_sub: int = 4  # sub-samples per render pixel side of the fixed geometry (a steep spot needs more than 2)
    check_frames: tuple = (-1,)  # indices of the frames also rendered in full (0-based; negative from the end)
    seed: int = 0
    estimate_every: int = 20  # per-frame retrievals on every n-th frame and the last (0: none)
    estimate_methods: tuple = ("parametric", "inverse")  # mitsuba_ir.analysis.sequence_estimates.ESTIMATE_METHODS
    texel_m: float | None = None  # the inverse method's texel size [m] (default: one FPA pixel's footprint)
    frame_exrs: bool = True  # an EXR per frame and band in frames/ (the camera EXR's channels on the window)
    agc: str = "linear"  # the GIF's and MP4's display AGC, one scale for the sequence (camera.display.AGC_MODES)
    los_jitter_urad: float = 0.0  # rms line-of-sight jitter between frames, per axis [urad] (the image moves)
    # or a jitter PSD (CSV: frequency_hz, psd_rad2_per_hz; relative to the spec's folder): the part slower than the
    # integration time moves the image from frame to frame (correlated), the faster part blurs every frame
    los_jitter_psd: str | None = None
    # with jitter: the per-frame parametric retrievals fit each frame's line-of-sight offset too (registered);
    # false: they assume the render's line of sight
    register_frames: bool = True
    # real cameras per band (camera presets with a NUC, e.g. {mwir: mwir_insb_14bit}): the frames in codes, the NUC
    # applied, converted back to electrons by the array's radiometric calibration (mitsuba_ir.camera.radiometric)
    presets: dict | None = None
    # readout fields set on top of every band's preset (config.readout.READOUT_FIELDS: prnu_percent, adc_bits, ...)
    readout: dict | None = None
    # the engagement's motion (mitsuba_ir.io.trajectory: range_m, aspect_deg, target_altitude_m as [start, end] over
    # the dwell, or file: a CSV of samples relative to the spec's folder); None: still, the scenario's engagement
    trajectory: dict | None = None
    # with a trajectory: each geometry block's atmosphere source (mitsuba_ir.config.atmospheres: engagement = LOWTRAN7
    # on the block's own path; shipped = the fixed tables of the scenario's engagement at every range)
    atmosphere: str = "engagement"
    # with a trajectory: a geometry block's largest change of the target image's length [FPA px] and of the elevation
    # [deg] (mitsuba_ir.analysis.sequence_geometry)
    geometry_tolerance_px: float = GEOMETRY_TOLERANCE_PX
    geometry_tolerance_deg: float = GEOMETRY_TOLERANCE_DEG
    # with a trajectory: the camera's line of sight follows the target (tracking: no smear of it), or holds during
    # each exposure and re-points between frames (step_stare: the target smears by its line-of-sight rate)
    camera_pointing: str = "tracking"
    # the tracker's error: it points where the target was tracking_lag_s ago (the target's image leads the boresight
    # by its line-of-sight rate x the lag; with a trajectory) [s], and off it by a constant tracking_bias_urad (the
    # target's angle from the boresight, x along a row and y down a column) [urad]; the frames move by both
    tracking_lag_s: float = 0.0
    tracking_bias_urad: tuple = (0.0, 0.0)

    def band_readout(self, band: str):
        """The band's real camera: its preset (``presets``) with the spec's ``readout`` fields on top.

        Parameters
        ----------
        band : str
            A band of ``presets``.

        Returns
        -------
        (CameraPreset, ReadoutSpec)
        """
        p = preset(self.presets[band])
        return p, with_readout_fields(p.readout, dict(self.readout or {}))

    def validate(self) -> None:
        """Raise ValueError (one line, naming the field) for a spec that cannot run: ranges, the frames' count against
        the dwell, the heating set-up's checks.
        """
        for name in ("power_w", "beam_radius_m", "thickness_m", "dwell_s", "dt_s", "spacing_m", "length_m",
                     "integration_time_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"sequence {name} must be finite and > 0, got {v!r}")
        if not 1 <= int(self.frames) <= 10000:
            raise ValueError(f"sequence frames must be within 1..10000, got {self.frames}")
        if any(b not in BAND_DETECTOR for b in self.bands) or not self.bands:
            raise ValueError(f"sequence bands must be among {sorted(BAND_DETECTOR)}, got {list(self.bands)}")
        if any(not -int(self.frames) <= int(i) < int(self.frames) for i in self.check_frames):
            raise ValueError(f"sequence check_frames must index the {self.frames} frames, got {list(self.check_frames)}")
        if not (isinstance(self.estimate_every, int) and self.estimate_every >= 0):
            raise ValueError(f"sequence estimate_every must be an integer >= 0, got {self.estimate_every!r}")

        if any(m not in ESTIMATE_METHODS for m in self.estimate_methods):
            raise ValueError(f"sequence estimate_methods must be among {list(ESTIMATE_METHODS)}, got "
                             f"{list(self.estimate_methods)}")
        if self.estimate_every and set(self.bands) != {"mwir", "lwir"}:
            raise ValueError("sequence estimate_every needs both bands (mwir, lwir); set it to 0 for one band")
        if not (isinstance(self.los_jitter_urad, (int, float)) and math.isfinite(self.los_jitter_urad)
                and self.los_jitter_urad >= 0):
            raise ValueError(f"sequence los_jitter_urad must be finite and >= 0, got {self.los_jitter_urad!r}")
        if self.los_jitter_psd is not None:
            if self.los_jitter_urad:
                raise ValueError("sequence los_jitter_urad and los_jitter_psd: give one of them")
            self.motion()  # the file read and its PSD checked (ValueError naming what is wrong)
        if self.agc not in AGC_MODES:
            raise ValueError(f"sequence agc must be one of {list(AGC_MODES)}, got {self.agc!r}")
        for band, name in (self.presets or {}).items():
            if band not in self.bands:
                raise ValueError(f"sequence presets names band {band!r}, not among the bands {list(self.bands)}")
            try:
                real_camera(name)
            except ValueError as exc:
                raise ValueError(f"sequence presets: {exc}") from None
            try:
                self.band_readout(band)
            except ValueError as exc:
                raise ValueError(f"sequence readout ({band}: {name}): {exc}") from None
        if self.readout and not self.presets:
            raise ValueError("sequence readout sets a real camera's fields: it needs presets (a camera preset with a "
                             "NUC per band, e.g. presets: {mwir: mwir_insb_14bit})")
        if self.texel_m is not None and not (math.isfinite(self.texel_m) and self.texel_m > 0):
            raise ValueError(f"sequence texel_m must be finite and > 0, got {self.texel_m!r}")
        for name in ("spp", "bins", "oversampling", "n_sub"):
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                raise ValueError(f"sequence {name} must be an integer >= 1, got {v!r}")
        if self.absorptivity is None and not resolved(self.heat_spec()).emissivity > 0:
            raise ValueError("sequence emissivity 0 with no absorptivity: Kirchhoff's laser absorptivity would be 0 "
                             "(the beam deposits nothing); give absorptivity or an emissivity > 0")
        self._check_motion()
        steps_per_frame = max(1, round(self.dwell_s / self.frames / self.dt_s))
        H.check_discretisation(H.ShellGrid.cylinder(DEFAULT.target_radius_m, self.length_m, self.spacing_m),
                               self.beam_radius_m, self.dwell_s, self.dwell_s / (self.frames * steps_per_frame),
                               self.thickness_m)

    def _check_motion(self) -> None:
        """The moving engagement's keys: the tolerances, the atmosphere source, the trajectory (read and checked)."""
        for name in ("geometry_tolerance_px", "geometry_tolerance_deg"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"sequence {name} must be finite and > 0, got {v!r}")
        try:
            canonical_atmosphere_source(self.atmosphere)
        except ValueError as exc:
            raise ValueError(f"sequence atmosphere: {exc}") from None
        if not (isinstance(self.tracking_lag_s, (int, float)) and math.isfinite(self.tracking_lag_s)
                and self.tracking_lag_s >= 0):
            raise ValueError(f"sequence tracking_lag_s must be finite and >= 0, got {self.tracking_lag_s!r}")
        b = tuple(self.tracking_bias_urad)
        if len(b) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in b):
            raise ValueError(f"sequence tracking_bias_urad must be two finite angles [x, y] in urad, got {list(b)!r}")
        if self.camera_pointing not in CAMERA_POINTING:
            raise ValueError(f"sequence camera_pointing must be one of {list(CAMERA_POINTING)}, got "
                             f"{self.camera_pointing!r}")
        _, blocks = sequence_blocks(self, DEFAULT)  # the trajectory read and checked (ValueError naming it)
        beam_elevation(self, DEFAULT)  # the laser's direction over the whole dwell
        n = 0 if blocks is None else len(blocks)
        if n > MAX_GEOMETRY_BLOCKS:
            raise ValueError(f"sequence trajectory: {n} geometry blocks (a render per band each, ~35 MB a band held); "
                             f"at most {MAX_GEOMETRY_BLOCKS}: raise geometry_tolerance_px (now "
                             f"{self.geometry_tolerance_px:g}) or geometry_tolerance_deg, or take fewer frames")

    def los_moves(self) -> bool:
        """Whether the image moves on the focal plane from frame to frame: line-of-sight jitter, a constant tracking
        bias, or a tracking lag on a trajectory (:func:`los_shifts`).

        Returns
        -------
        bool
        """
        return bool(self.los_jitter_urad or self.los_jitter_psd or any(self.tracking_bias_urad)
                    or (self.tracking_lag_s and self.trajectory))

    def heat_spec(self) -> HeatSpec:
        """The heating set-up of this sequence (its HeatSpec fields; the time step as given: :func:`heat_frames`
        aligns it with the frames).

        Returns
        -------
        HeatSpec
        """
        return HeatSpec(**{f.name: getattr(self, f.name) for f in dataclasses.fields(HeatSpec)
                           if hasattr(self, f.name)})

    def estimated_frames(self) -> list:
        """Indices of the frames the per-frame retrievals run on: every ``estimate_every``-th and the last.

        Returns
        -------
        list of int
        """
        n, k = int(self.frames), int(self.estimate_every)
        return sorted(set(range(k - 1, n, k)) | {n - 1}) if k > 0 else []

    def motion(self) -> Motion | None:
        """The line of sight's motion during a frame: the jitter PSD of ``los_jitter_psd`` (None without one).

        Returns
        -------
        Motion or None
        """
        if self.los_jitter_psd is None:
            return None
        try:
            f, s = read_jitter_psd(self.los_jitter_psd)
            return Motion(jitter_psd_hz=f, jitter_psd_rad2_hz=s, source=Path(self.los_jitter_psd).name)
        except ValueError as exc:
            raise ValueError(f"sequence los_jitter_psd: {exc}") from None

    def frame_times(self) -> np.ndarray:
        """The frames' times [s]: ``frames`` equal steps ending at ``dwell_s``.

        Returns
        -------
        ndarray
            [s].
        """
        return self.dwell_s * np.arange(1, int(self.frames) + 1) / int(self.frames)


def _spec_field(d: SequenceSpec, name: str, **limits):
    """A pydantic field with the dataclass ``d``'s default of ``name`` and its limits (finite unless said)."""
    from pydantic import Field  # lazy: pydantic loads only where it is used

    return Field(getattr(d, name), **({"allow_inf_nan": False} | limits))


def load_spec(spec) -> SequenceSpec:
    """A :class:`SequenceSpec` from a YAML file or a dict, validated by one typed model (:func:`_spec_model`: unknown
    keys, types -- an integer field takes an integer, a list field a list --, ranges, NaN and inf refused) and then
    :meth:`SequenceSpec.validate` (the relations between fields, the heating grid), before any work; every message
    is one line naming the file and the key.

    Parameters
    ----------
    spec : path-like or dict
        A YAML file or its content.

    Returns
    -------
    SequenceSpec
    """
    where = "sequence spec"
    if isinstance(spec, (str, Path)):
        where = f"sequence spec {spec}"
        spec = read_yaml(spec, "sequence spec") or {}
    if not isinstance(spec, dict):
        raise ValueError(f"{where}: must be a mapping of SequenceSpec fields")
    from pydantic import ValidationError  # lazy: pydantic loads only where it is used

    try:
        m = _spec_model().model_validate(spec)
    except ValidationError as exc:
        e = exc.errors()[0]
        key = ".".join(str(x) for x in e["loc"]) or "(top level)"
        if e["type"] == "extra_forbidden":
            valid = sorted(f.name for f in dataclasses.fields(SequenceSpec))
            raise ValueError(f"{where}: unknown key {key!r}; valid: {valid}") from None
        msg = e["msg"].removeprefix("Value error, ")
        raise ValueError(f"{where}: {key}: {msg}, got {e.get('input')!r}") from None
    kw = m.model_dump(exclude_unset=True)
    for k in ("bands", "check_frames", "estimate_methods"):
        if k in kw:
            kw[k] = tuple(kw[k])
    folder = None if where == "sequence spec" else Path(where.removeprefix("sequence spec ")).parent
    if kw.get("los_jitter_psd") is not None and folder is not None:  # relative to the spec file's folder
        kw["los_jitter_psd"] = str(folder / kw["los_jitter_psd"])
    traj = kw.get("trajectory")
    if folder is not None and isinstance(traj, dict) and isinstance(traj.get("file"), str) and \
            not Path(traj["file"]).is_absolute():
        kw["trajectory"] = {**traj, "file": str(folder / traj["file"])}
    s = SequenceSpec(**kw)
    try:
        s.validate()
    except ValueError as exc:
        raise ValueError(f"{where}: {str(exc).removeprefix('sequence ')}") from None
    return s


@functools.lru_cache(maxsize=1)
def _spec_model():
    # size: one typed field per SequenceSpec field (the model is the spec's one check), and its two validators
    """The sequence spec's typed model (pydantic, imported on first use): one field per :class:`SequenceSpec`
    field with its type and range."""
    # lazy: pydantic loads only where it is used
    from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictInt, field_validator


    d = SequenceSpec()
    f = functools.partial(_spec_field, d)  # a field with the dataclass' default and its limits

    class Spec(BaseModel):
        model_config = ConfigDict(extra="forbid")
        power_w: float = f("power_w", gt=0)
        beam_radius_m: float = f("beam_radius_m", gt=0)
        absorptivity: float | None = f("absorptivity", ge=0, le=1)
        material: Literal[tuple(MATERIALS)] = d.material
        conductivity_w_m_k: float | None = f("conductivity_w_m_k", gt=0)
        thickness_m: float = f("thickness_m", gt=0)
        emissivity: float | None = f("emissivity", ge=0, le=1)
        h_w_m2_k: float = f("h_w_m2_k", ge=0)
        jitter_m: float = f("jitter_m", ge=0)
        dwell_s: float = f("dwell_s", gt=0)
        dt_s: float = f("dt_s", gt=0)
        spacing_m: float = f("spacing_m", gt=0)
        length_m: float = f("length_m", gt=0)
        frames: StrictInt = Field(d.frames, ge=1, le=10000)
        bands: list[Literal[tuple(BAND_DETECTOR)]] = Field(list(d.bands), min_length=1)
        integration_time_s: float = f("integration_time_s", gt=0)
        spp: StrictInt = Field(d.spp, ge=1)
        bins: StrictInt = Field(d.bins, ge=1)
        oversampling: StrictInt = Field(d.oversampling, ge=1)
        n_sub: StrictInt = Field(d.n_sub, ge=1, le=64)
        check_frames: list[StrictInt] = list(d.check_frames)
        seed: StrictInt = Field(d.seed, ge=0)
        estimate_every: StrictInt = Field(d.estimate_every, ge=0)
        estimate_methods: list[Literal[tuple(ESTIMATE_METHODS)]] = list(d.estimate_methods)
        texel_m: float | None = f("texel_m", gt=0)
        frame_exrs: StrictBool = d.frame_exrs
        agc: Literal[AGC_MODES] = d.agc
        los_jitter_urad: float = f("los_jitter_urad", ge=0)
        los_jitter_psd: str | None = d.los_jitter_psd
        register_frames: StrictBool = d.register_frames
        presets: dict[Literal[tuple(BAND_DETECTOR)], str] | None = d.presets
        readout: dict[Literal[tuple(READOUT_FIELDS)], float] | None = d.readout

        @field_validator("bands", "check_frames", "estimate_methods", mode="before")
        @classmethod
        def _one_or_list(cls, v):
            return [v] if isinstance(v, (str, int)) and not isinstance(v, bool) else v

        @field_validator("bands", "estimate_methods")
        @classmethod
        def _distinct(cls, v):
            if len(set(v)) != len(v):
                raise ValueError("repeats an entry")
            return v

    from pydantic import create_model  # lazy: as above

    return create_model("SequenceSpecModel", __base__=Spec, **_motion_fields(d, f))


def _motion_fields(d: SequenceSpec, f) -> dict:
    """The moving engagement's fields of the spec's model: name -> (type, default or field with its limits)."""
    return {"trajectory": (dict | None, d.trajectory), "atmosphere": (str, d.atmosphere),
            "geometry_tolerance_px": (float, f("geometry_tolerance_px", gt=0)),
            "geometry_tolerance_deg": (float, f("geometry_tolerance_deg", gt=0)),
            "camera_pointing": (Literal[CAMERA_POINTING], d.camera_pointing),
            "tracking_lag_s": (float, f("tracking_lag_s", ge=0)),
            "tracking_bias_urad": (tuple[float, float], d.tracking_bias_urad)}


def texture_coordinates(points, length_m: float, spot_height_m: float, segments: int, shape) -> tuple:
    """Continuous texel coordinates (row, col) of world points (N, 3) [m] on the missile's side wall in a
    ``temperature_map`` of ``shape`` (the mesh's UV layout, :mod:`mitsuba_ir.physics.mesh_uv`), as Dr.Jit's bilinear
    texture lookup reads them.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        [m].
    length_m : float
        The mesh's length [m].
    spot_height_m : float
        [m].
    segments : int
        Facets around [1].
    shape : tuple of int
        The texture's (rows, columns).

    Returns
    -------
    rows, cols : ndarray
        [texels].
    """
    return UV.texel_coordinates(*UV.uv_of_points(points, length_m, spot_height_m, segments), shape)


def _thesis_per_frame(frames: dict, setups: list, block_of, spec, scenarios: list) -> ThesisTrack | None:
    """The thesis' two-band estimator (eq. 4.4, case 3) on every noisy frame at the MWIR hot-spot pixel (the same
    FPA pixel in both bands; each frame with its geometry block's band models), or None without both bands."""
    if set(frames) != {"mwir", "lwir"}:
        return

    fm, fl = frames["mwir"], frames["lwir"]
    r0m, _, c0m, _ = setups[0]["mwir"].op.window
    r0l, r1l, c0l, c1l = setups[0]["lwir"].op.window
    hr, hc = np.unravel_index(np.argmax(fm.signal[-1]), fm.signal[-1].shape)
    R, C = r0m + hr, c0m + hc  # FPA pixel
    if not (r0l <= R < r1l and c0l <= C < c1l):
        return
    s1 = np.maximum(fm.frame[:, hr, hc], 1.0)
    s2 = np.maximum(fl.frame[:, R - r0l, C - c0l], 1.0)
    T, E = np.empty(len(s1)), np.empty(len(s1))
    for j, (setup, sc) in enumerate(zip(setups, scenarios)):
        idx = np.flatnonzero(block_of == j)
        mm = BandModel.from_image(setup["mwir"].img, BAND_DETECTOR["mwir"], spec.integration_time_s, sc)
        ml = BandModel.from_image(setup["lwir"].img, BAND_DETECTOR["lwir"], spec.integration_time_s, sc)
        T[idx], E[idx] = (np.asarray(x, float) for x in fit_thesis(s1[idx], s2[idx], mm, ml, 3))
    return ThesisTrack(int(R), int(C), T, E)


def heat_frames(spec: SequenceSpec, sc, power_w: float | None = None):
    """(the heating run, index of each frame time in its saved times) for ``spec`` (``power_w`` [W] instead of the
    spec's, for the power fit: its trial powers do not repeat the run's MeltingWarning).

    Parameters
    ----------
    spec : SequenceSpec
        The sequence.
    sc : Scenario
        The scenario.
    power_w : float, optional
        [W].

    Returns
    -------
    tuple
        (HeatResult, frame indices).
    """
    if power_w is not None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", H.MeltingWarning)
            return _heat_frames(spec, sc, power_w)
    return _heat_frames(spec, sc, None)


def _heat_frames(spec: SequenceSpec, sc, power_w: float | None):
    if spec.material not in H.MATERIALS:
        raise ValueError(f"sequence material must be one of {', '.join(H.MATERIALS)}, got {spec.material!r}")
    steps_per_frame = max(1, round(spec.dwell_s / spec.frames / spec.dt_s))  # the time step aligned with the frames
    hs = dataclasses.replace(spec.heat_spec(), dt_s=spec.dwell_s / (spec.frames * steps_per_frame))
    heat = run_heat(hs, sc, save_every=steps_per_frame, power_w=power_w, elevation=beam_elevation(spec, sc))
    return heat, [int(np.argmin(np.abs(heat.times_s - t))) for t in spec.frame_times()]


#: samples of a moving engagement's elevation over the dwell for the laser's direction (linear between them)
BEAM_SAMPLES = 129


def beam_elevation(spec: SequenceSpec, sc):
    """The laser's elevation (it rides with the camera) over the dwell: None still (the scenario's), one value where
    the trajectory's elevation does not change, else ``(times [s], elevations [deg])`` at :data:`BEAM_SAMPLES` times.

    Parameters
    ----------
    spec : SequenceSpec
        The sequence.
    sc : Scenario
        The scenario.

    Returns
    -------
    None, float or tuple
    """
    tr = spec_trajectory(spec, sc)
    if tr is None:
        return None
    t = np.linspace(0.0, float(spec.dwell_s), BEAM_SAMPLES)
    try:
        el = tr.geometry(t).elevation_deg
    except ValueError as exc:  # a TrajectoryError: the samples do not reach t = 0
        raise ValueError(f"sequence {exc} (the laser heats from t = 0: the trajectory must cover the whole dwell)") \
            from None
    return float(el[0]) if np.ptp(el) == 0 else (tuple(t), tuple(float(e) for e in el))


def frame_textures(heat, frame_k, sc, segments: int) -> dict:
    """{saved index: the frame's temperature_map texture [K]}, the body temperature beyond the computed stretch.

    Parameters
    ----------
    heat : HeatResult
        The run.
    frame_k : sequence of int
        Saved indices.
    sc : Scenario
        The scenario.
    segments : int
        Facets around [1].

    Returns
    -------
    dict of int to ndarray
        [K].
    """
    return {k: H.texture(heat, k, sc.target_length_m, sc.hotspot_height_m, segments, outside_k=sc.body_temperature_k)
            for k in set(frame_k)}


def _fast_map(b: dict, spec: SequenceSpec, sc, segments: int, tex_shape) -> dict:
    """What every frame of one band reuses: only the hits on the computed stretch of the side change temperature
    (the textures hold the body temperature elsewhere, and the caps read it), so the emission of the rest is the
    start's, once; their texel coordinates, emissivities, pixels and start radiance."""
    g = b.g
    side = np.abs(g.n[:, 2]) < 0.5
    act = side & (np.abs(g.p[:, 2]) <= 0.5 * spec.length_m + 2 * spec.spacing_m)
    t_body = np.full(len(g.p), float(sc.body_temperature_k))
    return {"rc": texture_coordinates(g.p[act], sc.target_length_m, sc.hotspot_height_m, segments, tex_shape),
            "e0": g.emission(t_body), "eps": g.eps[:, act], "pix": g.pixel[act], "b0": g.planck(t_body[act]),
            "w": g.weight[act]}


def frame_signals(b: dict, textures: dict, frame_k, shifts=None) -> np.ndarray:
    """(n_frames, h, w) mean photo-electrons of one band's window: S_bg + O[F + E(T)] (F the target's path-radiance
    excess and reflections on the crop), the temperatures the full render would read (each frame's texture at the
    render's hits); ``shifts`` (n_frames, 2): each frame's line-of-sight offset on the focal plane [render pixels].

    Parameters
    ----------
    b : dict
        The band's set-up.
    textures : dict of int to ndarray
        [K].
    frame_k : sequence of int
        Saved indices.
    shifts : ndarray, optional
        Line-of-sight offsets [render px].

    Returns
    -------
    ndarray, shape (n_frames, h, w)
        [e-].
    """
    out = [b.op.s_bg + b.op(field, shift_px=None if shifts is None else shifts[j])
           for j, field in enumerate(frame_fields(b, textures, frame_k))]
    return np.maximum(np.array(out), 0.0)


def sequence_signals(setups: list, block_of, band: str, textures: dict, frame_k, shifts=None) -> np.ndarray:
    """(n_frames, h, w) mean photo-electrons of one band's frames, each from its geometry block's render
    (:func:`frame_signals`; one block when still).

    Parameters
    ----------
    setups : list of dict
        Each block's {band: BandSetup}.
    block_of : ndarray of int
        Each frame's block.
    band : str
        The band.
    textures : dict of int to ndarray
        [K].
    frame_k : sequence of int
        Each frame's saved index.
    shifts : ndarray, optional
        Line-of-sight offsets per frame [render px].

    Returns
    -------
    ndarray, shape (n_frames, h, w)
        [e-].
    """
    block_of = np.asarray(block_of)
    out = None
    for j, setup in enumerate(setups):
        idx = np.flatnonzero(block_of == j)
        if len(idx):
            Sj = frame_signals(setup[band], textures, [frame_k[i] for i in idx], None if shifts is None else shifts[idx])
            out = np.empty((len(block_of), *Sj.shape[1:])) if out is None else out
            out[idx] = Sj
    return out


def frame_fields(b: dict, textures: dict, frame_k):
    """Each frame's radiance above the background on the band's render crop, (K, h, w) [W m-2 sr-1 nm-1]: the
    target's fixed part (path-radiance excess, reflections), its emission at the start, and the change of the
    heated hits' emission at the frame's texture (what :func:`frame_signals` puts through the camera).

    Parameters
    ----------
    b : BandSetup
        The band's set-up (its ``fast`` map set).
    textures : dict of int to ndarray
        [K].
    frame_k : sequence of int
        Saved indices.

    Yields
    ------
    ndarray, shape (K, h, w)
        [W m-2 sr-1 nm-1].
    """
    g, fm = b.g, b.fast
    x0, y0, w, h = g.crop
    for k in frame_k:
        d = fm["eps"] * (g.planck(UV.bilinear(textures[k], *fm["rc"])) - fm["b0"]) * fm["w"]
        de = np.stack([np.bincount(fm["pix"], weights=d[i], minlength=h * w) for i in range(len(d))])
        yield b.f0 + fm["e0"] + de.reshape(-1, h, w)


def los_shifts(spec, sc, image) -> np.ndarray:
    """(n_frames, 2) line-of-sight offsets [render pixels] (rows, cols): independent Gaussian draws per frame and
    axis of ``spec.los_jitter_urad`` rms [urad] (seeded), or with ``spec.los_jitter_psd`` the exposure averages of
    a seeded record with that PSD at the frame times (correlated from frame to frame:
    :func:`~mitsuba_ir.camera.temporal.los_series`), plus the tracker's error
    (:func:`~mitsuba_ir.analysis.sequence_geometry.tracking_offsets`), an angle x range / the render's object-plane
    pixel; zeros without either.

    Parameters
    ----------
    spec : SequenceSpec
        The sequence.
    sc : Scenario
        The scenario.
    image : SpectralImage
        The render.

    Returns
    -------
    ndarray, shape (n_frames, 2)
        [render px].
    """
    n = int(spec.frames)
    px_per_rad = float(image.header.range_m) / float(image.header.object_plane_pixel_m)
    seed = (spec.seed * 7919 + 104729) % 2**32
    tracker = tracking_offsets(spec, sc)[:, ::-1] * px_per_rad  # (x, y) -> (rows, cols)
    mo = spec.motion()
    if mo is not None:  # the exposure-averaged angle of a record with the PSD, at the frame times; (x, y) -> (rows, cols)
        ang = temporal.los_series(mo.jitter_psd_hz, mo.jitter_psd_rad2_hz, spec.frame_times(),
                                  float(spec.integration_time_s), seed)
        return ang[:, ::-1] * px_per_rad + tracker
    if not spec.los_jitter_urad:
        return tracker
    rms_px = spec.los_jitter_urad * 1e-6 * px_per_rad
    return np.random.default_rng(seed).normal(0.0, rms_px, (n, 2)) + tracker


@dataclasses.dataclass
class PowerFit:
    """The laser power that explains every frame (:func:`fit_absorbed_power`).

    Attributes
    ----------
    power_w, power_sigma_w : float
        The power and its 1-sigma from the camera noise [W].
    chi2_per_pixel : float
        The whitened misfit per pixel at the optimum [1].
    evaluations : int
        Heating-model runs.
    cpu_s : float
        CPU time [s].
    true_power_w : float
        The spec's power [W].
    peak_temperature_k, peak_temperature_sigma_k : list of float
        The joint estimate of the skin's peak at every frame and its 1-sigma [K].
    systematics : dict, optional
        :func:`power_fit_systematics`, where it ran.
    """

    power_w: float
    power_sigma_w: float
    chi2_per_pixel: float
    evaluations: int
    cpu_s: float
    true_power_w: float
    peak_temperature_k: list
    peak_temperature_sigma_k: list
    systematics: dict | None = None

    def to_dict(self) -> dict:
        """The fit as ``power_fit.json`` holds it (``systematics`` only where computed).

        Returns
        -------
        dict
        """
        out = dataclasses.asdict(self)
        if out["systematics"] is None:
            del out["systematics"]
        return out


def fit_absorbed_power(res: SequenceResult, spec: SequenceSpec, scenario=None, bounds=(0.3, 3.0),
                       model=None) -> PowerFit:
    """The laser power [W] (with the skin's absorptivity as modelled: the absorbed power alpha P scales with it)
    that best explains every noisy frame of every band jointly, the heating model as the link between frames:
    least squares over the windows' pixels, whitened by the noise model's sigma, on ``bounds`` x the spec's power
    (bounded Brent). 1-sigma from the Fisher information (d S / d P by central differences). The frames and the
    fit share the fixed-geometry map (its own error against full renders: ``res.checks``).  ``model``: the spec
    the estimator assumes (default ``spec``, the one that made the frames; :func:`power_fit_systematics`).

    Parameters
    ----------
    res : SequenceResult
        The sequence's frames and set-up.
    spec : SequenceSpec
        The sequence.
    scenario : Scenario, optional
        The scenario.
    bounds : tuple of float
        The search range, relative to the spec's power [1].
    model : SequenceSpec, optional
        The estimator's model (default: the spec).

    Returns
    -------
    PowerFit
    """
    sc = scenario or DEFAULT
    segments = res.segments
    bands = res.bands
    frames = res.frames
    n_eval = [0]

    assumed = spec if model is None else model

    def signals(power):
        n_eval[0] += 1
        heat, fk = heat_frames(assumed, sc, power)
        tex = frame_textures(heat, fk, sc, segments)
        return {band: sequence_signals(res.block_bands or [bands], res.block_of, band, tex, fk, res.los_shift_px)
                for band in bands}

    used = {bd: _used_pixels(frames[bd]) for bd in bands}

    def chi2(power):
        S = signals(power)
        return float(sum(np.sum(((frames[bd].frame - frames[bd].dark_e - S[bd]) / frames[bd].noise)[used[bd]] ** 2)
                         for bd in bands))

    p0 = spec.power_w
    t0 = time.process_time()
    sol = minimize_scalar(chi2, bounds=(bounds[0] * p0, bounds[1] * p0), method="bounded",
                          options={"xatol": 1e-5 * p0})
    h = 1e-3 * sol.x
    sp, sm = signals(sol.x + h), signals(sol.x - h)
    fisher = sum(np.sum(((sp[bd] - sm[bd]) / (2 * h) / frames[bd].noise)[used[bd]] ** 2) for bd in bands)
    n_px = sum(int(np.count_nonzero(used[bd])) for bd in bands)
    sigma = float(1 / math.sqrt(fisher))
    # the joint estimate over time: the heating model's peak at the fitted power, its 1-sigma from the power's
    hat, fk = heat_frames(assumed, sc, sol.x)
    hi, _ = heat_frames(assumed, sc, sol.x + h)
    pk = hat.peak_temperature_k[fk]
    pk_sigma = np.abs(hi.peak_temperature_k[fk] - pk) / h * sigma
    return PowerFit(float(sol.x), sigma, float(sol.fun) / n_px, n_eval[0], time.process_time() - t0, float(p0),
                    [float(x) for x in pk], [float(x) for x in pk_sigma])


#: the heating model's inputs an engagement knows only roughly (the systematics of the joint estimate)
SYSTEMATIC_PARAMS = ("conductivity_w_m_k", "thickness_m", "absorptivity", "beam_radius_m")


def power_fit_systematics(res: SequenceResult, spec: SequenceSpec, fit: PowerFit, rel: float = 0.2, scenario=None,
                          progress=None) -> dict:
    """The joint estimate against a model that differs from the truth: the frames (made with ``spec``) fitted again
    with each of SYSTEMATIC_PARAMS off by -``rel`` and +``rel`` in the estimator's model.  A model low by 20 % on
    frames of the nominal truth reads as frames of a truth 20 % high to a nominal model (to first order, as the
    fitted values move).  Returns {"relative_error": rel, "rows": [{param, factor, power_w, power_error_w,
    peak_error_k (the last frame's joint peak against the truth)}], "systematic": {param: half the +/- spread of
    the power [W] and of the last peak [K]}, "power_systematic_w", "peak_systematic_k" (in quadrature over the
    parameters: each known to +-rel at 1 sigma), "power_total_sigma_w" (with the camera's 1-sigma)}.

    Parameters
    ----------
    res : SequenceResult
        The sequence's frames and set-up.
    spec : SequenceSpec
        The sequence.
    fit : PowerFit
        :func:`fit_absorbed_power`.
    rel : float
        The model's relative error [1].
    scenario : Scenario, optional
        The scenario.
    progress : callable, optional
        ``progress(advance, description)``.

    Returns
    -------
    dict
        Per parameter the refitted power [W] and the systematic [W].
    """
    sc = scenario or DEFAULT
    truth_peak = float(np.asarray(res.peak_temperature_k)[-1])
    nominal = {"conductivity_w_m_k": H.MATERIALS[spec.material].conductivity_w_m_k
               if spec.conductivity_w_m_k is None else spec.conductivity_w_m_k,
               "absorptivity": resolved(spec.heat_spec(), sc).emissivity if spec.absorptivity is None
               else spec.absorptivity}
    rows, syst = [], {}
    for name in SYSTEMATIC_PARAMS:
        v0 = float(nominal.get(name, getattr(spec, name)))
        got = []
        for f in (1.0 - rel, 1.0 + rel):
            value = min(v0 * f, 1.0) if name == "absorptivity" else v0 * f
            g = fit_absorbed_power(res, spec, sc, model=dataclasses.replace(spec, **{name: value}))
            row = {"param": name, "factor": f, "value": value, "power_w": g.power_w,
                   "power_error_w": g.power_w - fit.power_w,
                   "peak_error_k": g.peak_temperature_k[-1] - truth_peak}
            rows.append(row)
            got.append(row)
            if progress is not None:
                progress(1, f"systematics: {name} x {f:g}")
        syst[name] = {"power_w": abs(got[1]["power_w"] - got[0]["power_w"]) / 2,
                      "peak_k": abs(got[1]["peak_error_k"] - got[0]["peak_error_k"]) / 2}
    p_sys = math.sqrt(sum(v["power_w"] ** 2 for v in syst.values()))
    t_sys = math.sqrt(sum(v["peak_k"] ** 2 for v in syst.values()))
    return {"relative_error": rel, "rows": rows, "systematic": syst, "power_systematic_w": p_sys,
            "peak_systematic_k": t_sys, "power_total_sigma_w": math.hypot(p_sys, fit.power_sigma_w),
            "meaning": f"each of {', '.join(SYSTEMATIC_PARAMS)} known to +-{100 * rel:g} % (1 sigma): half the spread "
                       "of the refits at -/+ that, in quadrature over the parameters; the camera's 1-sigma "
                       "(power_sigma_w) assumes the model exact"}


def run_sequence(spec: SequenceSpec, out_dir, scenario=None, progress=None) -> SequenceResult:
    """Heat, render once per band, make every frame by the fixed-geometry forward map, check ``spec.check_frames``
    against full renders, and retrieve on every ``estimate_every``-th frame. ``out_dir/work`` holds the scenes it
    renders; :func:`mitsuba_ir.report.sequence.write_all` writes the results. ``progress(advance, description)``.
    Returns a dict of the numbers and the CPU seconds of each stage.

    Parameters
    ----------
    spec : SequenceSpec
        The sequence.
    out_dir : path-like
        Working files go to ``out_dir/work``.
    scenario : Scenario, optional
        The scenario.
    progress : callable, optional
        ``progress(advance, description)``.

    Returns
    -------
    SequenceResult
    """
    spec.validate()
    sc = scenario or DEFAULT
    work = Path(out_dir) / "work"
    work.mkdir(parents=True, exist_ok=True)
    tick = progress or (lambda n, d: None)
    cpu = {}

    t0 = time.process_time()  # 1. the heating model at the frame times
    heat, frame_k = heat_frames(spec, sc)
    tick(1, "heating")
    cpu["heat"] = time.process_time() - t0

    t0 = time.process_time()  # 2. one render per band and geometry block: the skin at the start temperature
    geom, blocks = sequence_blocks(spec, sc)
    motions = block_motions(spec, sc, blocks)
    setups, scenarios, segments = _render_blocks(spec, sc, work, heat, tick, geom, blocks, motions)
    bands = setups[0]
    block_of = _block_of(blocks, int(spec.frames))
    cpu["render"] = time.process_time() - t0

    t0 = time.process_time()  # 3. the frames (each frame's texture, as a full render would read it)
    textures = frame_textures(heat, frame_k, sc, segments)
    moved = spec.los_moves()
    shifts = los_shifts(spec, sc, next(iter(bands.values())).img)  # one line of sight for both bands
    frames = {}
    for ib, band in enumerate(bands):
        for setup in setups:
            setup[band].fast = _fast_map(setup[band], spec, sc, segments, textures[frame_k[0]].shape)
        S = sequence_signals(setups, block_of, band, textures, frame_k, shifts if moved else None)
        frames[band] = _noisy_frames(bands[band].op.model, S, spec, ib, bands[band], band, sc)
        tick(1, f"frames {band}")
    thesis = _thesis_per_frame(frames, setups, block_of, spec, scenarios)
    cpu["frames"] = time.process_time() - t0

    t0 = time.process_time()  # 4. full renders of some frames through the camera: the fast frames' check
    checks = _full_render_checks(spec, scenarios, setups, block_of, frames, textures, frame_k, tick, motions)
    cpu["checks"] = time.process_time() - t0

    res = SequenceResult(spec.frame_times(), heat.peak_temperature_k[frame_k], frames, bands, checks, cpu, heat,
                         segments, float(spec.integration_time_s), shifts if moved else None, thesis,
                         geometry=geom, blocks=blocks, block_bands=setups,
                         frame_geometry=frame_coordinates(geom, sc, int(spec.frames)))
    if spec.estimated_frames():  # 5. per-frame retrievals (parametric, inverse) on every estimate_every-th frame
        t0 = time.process_time()
        try:
            res.estimates = _block_estimates(res, spec, scenarios, block_of, tick)
        except (ValueError, np.linalg.LinAlgError) as exc:  # the frames and checks are still written
            warnings.warn(f"per-frame retrievals failed ({str(exc).splitlines()[0]}); the sequence is written without "
                          "them", RuntimeWarning, stacklevel=2)
        cpu["estimates"] = time.process_time() - t0
    return res


def n_steps(spec: SequenceSpec, scenario=None) -> int:
    """The progress steps of :func:`run_sequence`: heating, a render per band and geometry block, the frames per
    band, the checked frames, the retrievals.

    Parameters
    ----------
    spec : SequenceSpec
        The sequence.
    scenario : Scenario, optional
        The scenario.

    Returns
    -------
    int
    """
    blocks = sequence_blocks(spec, scenario or DEFAULT)[1]
    n_blocks = 1 if blocks is None else len(blocks)
    return (1 + (n_blocks + 1) * len(spec.bands) + len({int(i) % spec.frames for i in spec.check_frames})
            + len(spec.estimated_frames()) * len(spec.estimate_methods))


#: how the camera points during a moving engagement (the spec's ``camera_pointing``)
CAMERA_POINTING = ("tracking", "step_stare")


def sequence_blocks(spec: SequenceSpec, sc) -> tuple:
    """(each frame's engagement, its geometry blocks), (None, None) still: the blocks by the image's length and the
    elevation (:func:`~mitsuba_ir.analysis.sequence_geometry.geometry_blocks`), a step-staring camera's also by its
    smear, the estimated frames their references.

    Parameters
    ----------
    spec : SequenceSpec
        The sequence.
    sc : Scenario
        The scenario.

    Returns
    -------
    tuple
        (EngagementGeometry or None, GeometryBlocks or None).
    """
    geom = engagement_geometry(spec, sc)
    if geom is None:
        return None, None
    smear = smear_px(los_rate_fpa(spec, sc), spec.integration_time_s, sc) if spec.camera_pointing == "step_stare" \
        else None
    return geom, geometry_blocks(geom, sc, spec.geometry_tolerance_px, spec.geometry_tolerance_deg,
                                 spec.estimated_frames(), smear)


def block_motions(spec: SequenceSpec, sc, blocks) -> list:
    """Each geometry block's line-of-sight motion during a frame (:class:`~mitsuba_ir.config.motion.Motion` or
    None): the spec's jitter PSD, and with ``camera_pointing: step_stare`` the block's reference frame's
    line-of-sight rate (:func:`~mitsuba_ir.analysis.sequence_geometry.los_rate_fpa`).

    Parameters
    ----------
    spec : SequenceSpec
        The sequence.
    sc : Scenario
        The scenario.
    blocks : GeometryBlocks or None
        The blocks (None: still, one).

    Returns
    -------
    list
    """
    base = spec.motion()
    if blocks is None or spec.camera_pointing != "step_stare":
        return [base] * (1 if blocks is None else len(blocks))
    rate = los_rate_fpa(spec, sc)
    return [dataclasses.replace(base, los_rate_rad_s=tuple(rate[r])) if base is not None
            else Motion(los_rate_rad_s=tuple(float(v) for v in rate[r])) for r in blocks.reference]


def _block_estimates(res: SequenceResult, spec: SequenceSpec, scenarios: list, block_of, tick) -> FrameEstimates:
    """The per-frame retrievals, each estimated frame on its own geometry block's render (the estimated frames are
    the blocks' references), merged in frame order."""
    idx = spec.estimated_frames()
    parts = []
    for j, setup in enumerate(res.block_bands):
        mine = [i for i in idx if block_of[i] == j]
        if mine:
            view = dataclasses.replace(res, bands=setup)
            parts.append(estimate_frames(view, spec, spec.estimate_methods, scenarios[j], tick, frames=mine))
    return parts[0] if len(parts) == 1 else merge_estimates(parts)


def merge_estimates(parts: list) -> FrameEstimates:
    """One :class:`FrameEstimates` of several (disjoint frames), in frame order; CPU times summed.

    Parameters
    ----------
    parts : list of FrameEstimates
        The parts.

    Returns
    -------
    FrameEstimates
    """
    frames = [i for p in parts for i in p.frames]
    order = np.argsort(frames, kind="stable")
    out = FrameEstimates([frames[k] for k in order], [[t for p in parts for t in p.time_s][k] for k in order], {})
    for p in parts:
        for m, v in p.cpu_s.items():
            out.cpu_s[m] = out.cpu_s.get(m, 0.0) + v
    for m in ESTIMATE_METHODS:
        cols = [getattr(p, m) for p in parts]
        if all(c is not None for c in cols):
            merged = {}
            for key in cols[0]:
                per_frame = all(isinstance(c[key], (list, tuple, np.ndarray)) and len(c[key]) == len(p.frames)
                                for c, p in zip(cols, parts))
                same = not per_frame and all(np.array_equal(c[key], cols[0][key]) for c in cols)
                # a column, or a value of the run that is the same for all; one that is not (the texels' size
                # at each block's range) becomes a column, each frame its block's
                vals = [x for c, p in zip(cols, parts) for x in (c[key] if per_frame else [c[key]] * len(p.frames))]
                merged[key] = cols[0][key] if same else [vals[k] for k in order]
            setattr(out, m, merged)
    return out


def _render_blocks(spec: SequenceSpec, sc, work: Path, heat, tick, geom, blocks, motions) -> tuple[list, list, int]:
    # size: the spec, the scenario, where and what to render (the heating, the blocks and their motions), progress
    """([{band: its :class:`BandSetup`} per geometry block], [each block's scenario], the mesh's segments): one render
    per band and block with the skin at the start temperature; still (``geom`` None): one block, the scenario's
    engagement and atmosphere. A moving sequence's blocks share one FPA window per band (the union of their own)."""
    if geom is None:
        scenarios, atmospheres, dirs = [sc], [None], [work]
    else:
        source = canonical_atmosphere_source(spec.atmosphere)
        scenarios = [block_scenario(geom, int(r), sc) for r in blocks.reference]
        atmospheres = [None if source == "shipped" else atmosphere_for(source, s) for s in scenarios]
        dirs = [work / f"block_{j:03d}" for j in range(len(scenarios))]
    renders, segments = [], 0
    for s, atm, d in zip(scenarios, atmospheres, dirs):
        d.mkdir(parents=True, exist_ok=True)
        r, segments = _render_images(spec, s, d, heat, atm, tick)
        renders.append(r)
    reach = 0
    if spec.los_moves():  # the frames' largest offset [render px]: the kernels reach it
        img = next(iter(renders[0].values()))[0]
        reach = int(math.ceil(float(np.max(np.abs(los_shifts(spec, sc, img)), initial=0.0)))) + 1
    windows = {band: None for band in spec.bands}
    if len(renders) > 1:  # one window per band for every block: the union of the blocks' own
        for band in windows:
            w = [operator_window(r[band][0]) for r in renders]
            windows[band] = (min(x[0] for x in w), max(x[1] for x in w), min(x[2] for x in w), max(x[3] for x in w))
    setups = [{band: _band_setup(img, xml, band, spec, s, reach, windows[band], m) for band, (img, xml) in r.items()}
              for r, s, m in zip(renders, scenarios, motions)]
    return setups, scenarios, segments


def _render_images(spec: SequenceSpec, sc, work: Path, heat, atmosphere, tick) -> tuple[dict, int]:
    """({band: (its render, its scene)}, the mesh's segments) in ``work``: the skin at the start temperature."""
    cfg = DetecConfig(scenario=sc, oversampling=spec.oversampling, spp=spec.spp, skin_temperature_file="skin.npy",
                      **({} if atmosphere is None else {"atmosphere": atmosphere,
                                                        "los_azimuth_deg": sc.los_azimuth_deg}))
    write_scene_files(work, cfg)
    np.save(work / "skin.npy", H.texture(heat, 0, sc.target_length_m, sc.hotspot_height_m, cfg.segments,
                                         outside_k=sc.body_temperature_k))
    out = {}
    for band in spec.bands:
        xml = work / f"detec_{band}.xml"
        out[band] = (render_scene(xml, None, None, spp=spec.spp, bins=spec.bins, seed=spec.seed).image, xml)
        tick(1, f"render {band}")
    return out, cfg.segments


def _band_setup(img, xml: Path, band: str, spec: SequenceSpec, sc, reach: int, window=None,
                motion=None) -> BandSetup:
    # size: one band's render, its scene, the spec and scenario, and the operator's reach, window and motion
    """One band's :class:`BandSetup` of its render: the target geometry, the camera operator (on ``window``, default
    its own; ``motion`` the block's line-of-sight motion), the fixed radiance above the background and the constant
    and reflected signals."""
    g = TargetGeometry.from_image(img, scene_xml=xml, n_sub=spec.n_sub)
    op = CameraOperator(img, BAND_DETECTOR[band], spec.integration_time_s, sc, window=window, motion=motion,
                        kernel_margin_px=reach)
    cov = g.coverage()
    lp_t = np.asarray(img.header.path_radiance_target, float)
    s_const = op.s_bg + op(cov[None] * (lp_t - op.bg)[:, None, None])
    refl = reflected_on_crop(img)
    f0 = cov[None] * (lp_t - op.bg)[:, None, None] + refl  # the target's fixed radiance above the background
    return BandSetup(img, g, op, f0, s_const, op(refl), xml, refl=refl)


def _noisy_frames(cam, S: np.ndarray, spec: SequenceSpec, ib: int, setup: BandSetup | None = None,
                  band: str | None = None, sc=None) -> BandFrames:
    # size: the band's camera, signals and spec, and where a real array's window lies (its set-up, band, scenario)
    """The band's frames through its camera ``cam`` (a :class:`~mitsuba_ir.camera.model.CameraModel`): per frame of
    the mean signals ``S`` (n, h, w) [e-], the camera's own noise (Poisson signal and dark charge, read noise, full
    well) with an independent seed; saturation recorded per pixel. With a real array for the band
    (``spec.presets``): :func:`_real_frames`."""
    if spec.presets and band in spec.presets:
        return _real_frames(cam, S, spec, ib, setup, band, sc or DEFAULT)
    nz = cam.noise(S)
    terms = {k: np.broadcast_to(np.asarray(v, float), S.shape) for k, v in nz.items()
             if k in NOISE_NAMES or k == "total"}
    dark = float(nz["dark_current_e_s"]) * spec.integration_time_s
    fr, sat = [], []
    with warnings.catch_warnings():  # saturation is recorded per pixel instead
        warnings.simplefilter("ignore", SaturationWarning)
        for i in range(len(S)):
            f_i, s_i = cam.frame(S[i], {k: v[i] for k, v in terms.items()}, dark,
                                 seed=(spec.seed * 1000003 + 7919 * (ib + 1) + i) % 2**32)
            fr.append(f_i)
            sat.append(s_i)
    return BandFrames(S, terms["total"], np.array(fr, float), dark, np.array(sat))


def _used_pixels(f: BandFrames) -> np.ndarray:
    """(n, h, w) the frames' pixels a fit uses: not saturated, and a real array's trusted ones."""
    m = ~np.asarray(f.saturated, bool)
    return m & f.good[None] if f.good is not None else m


def _real_frames(cam, S: np.ndarray, spec: SequenceSpec, ib: int, setup: BandSetup, band: str, sc) -> BandFrames:
    # size: the band's camera, signals and spec, its set-up, band and scenario
    """A real array's frames on the band's window: its fixed pattern, NUC and radiometric calibration made on the
    whole FPA (as for one camera frame), each frame's raw codes on the window corrected by the NUC in floating point
    and converted back to photo-electrons (:mod:`mitsuba_ir.camera.radiometric`), the dark charge added back (the
    ideal frames' convention); the conversion's variance in the noise, its bad and defective pixels recorded."""
    p, ro = spec.band_readout(band)
    real = dataclasses.replace(cam, readout=ro, scenario=dataclasses.replace(cam.scenario, **p.scenario))
    h = setup.img.header
    fpa = fpa_layout(setup.img.radiance.shape, h.oversampling)[2:]
    band_m = h.band_m
    fp = real.fixed_pattern(fpa)
    table = calibrated(real, band_m, fpa, spec.seed, fp)
    rc = radiometric_calibration(real, band_m, table, fpa, spec.seed, fp)
    r0, r1, c0, c1 = setup.op.window
    win = (slice(r0, r1), slice(c0, c1))
    fp_w = fp.window(win)
    gain, offset = table.gain[win], table.offset_dn[win]
    nz = real.noise(S)
    terms = {k: np.broadcast_to(np.asarray(v, float), S.shape) for k, v in nz.items()
             if k in NOISE_NAMES or k == "total"}
    dark = float(nz["dark_current_e_s"]) * spec.integration_time_s
    fr, sat = [], []
    top = real.digital.max_dn
    for i in range(len(S)):
        dn, _, s_i = real.digital_frame(S[i], {k: v[i] for k, v in terms.items()}, dark,
                                        (spec.seed * 1000003 + 7919 * (ib + 1) + i) % 2**32, fp_w)
        fr.append(replace_bad_pixels(rc.to_electrons(gain * dn + offset), ~rc.good[win]) + dark)
        sat.append(s_i | (dn >= top))
    conv = rc.variance_e2(np.maximum(S, 0.0))
    return BandFrames(S, np.sqrt(terms["total"] ** 2 + conv), np.array(fr, float), dark, np.array(sat), conv,
                      rc.good[win])


def _full_render_checks(spec: SequenceSpec, scenarios: list, setups: list, block_of, frames: dict, textures: dict,
                        frame_k, tick, motions=None) -> list:
    # size: the spec, each geometry block's scenario and set-ups, the frames and their textures
    """Full renders of ``spec.check_frames`` through the camera (each frame's geometry block's scene), CHECK_SEEDS
    seeds at CHECK_SPP_FACTOR x the spp: per frame and band, the fast frame's hot pixel and bright pixels against the
    renders' mean and its standard error (the Monte Carlo error)."""
    times = spec.frame_times()
    checks = []
    for i in sorted({int(i) % spec.frames for i in spec.check_frames}):
        k = frame_k[i]
        bands, sc = setups[int(block_of[i])], scenarios[int(block_of[i])]
        motion = spec.motion() if motions is None else motions[int(block_of[i])]
        np.save(bands[next(iter(bands))].xml.parent / f"skin_{i}.npy", textures[k])
        for band, b in bands.items():
            rs, cs = window_slices(b.op)
            full = []
            for s in range(CHECK_SEEDS):
                img = render_scene(b.xml, None, {"temperature_map": f"skin_{i}.npy"}, spp=CHECK_SPP_FACTOR * spec.spp,
                                   bins=spec.bins, seed=spec.seed + 101 * (s + 1)).image
                cam = run_camera(img, BAND_DETECTOR[band], spec.integration_time_s, scenario=sc, seed=s,
                                 motion=motion)
                full.append(cam.signal_e[rs, cs])
            # the fast frame on the render's own line of sight (the full renders have no jitter)
            moved = spec.los_moves()
            fast = frame_signals(b, textures, [k])[0] if moved else frames[band].signal[i]
            checks.append({"frame": i, "time_s": float(times[i]), "band": band, **_check_row(fast, np.array(full))})
        tick(1, f"check frame {i}")
    return checks


def _check_row(fast: np.ndarray, full: np.ndarray) -> dict:
    """One check's numbers: the fast frame against the full renders' mean. The fast path inherits the one render's
    Monte Carlo error (its reflection layers; bounded here by a whole render's at that spp: the check renders'
    scatter x sqrt(CHECK_SPP_FACTOR)), the checks their mean's."""
    mean = full.mean(0)
    single = full.std(0, ddof=1) * math.sqrt(CHECK_SPP_FACTOR)
    se = np.sqrt(full.var(0, ddof=1) / len(full) + single ** 2)
    bg = float(np.median(mean))
    bright = (mean - bg) > 0.1 * (mean.max() - bg)
    z = (fast - mean) / np.maximum(se, 1e-12 * mean.max())
    hot = np.unravel_index(np.argmax(fast), fast.shape)
    return {"hot_fast_e": float(fast[hot]), "hot_full_e": float(mean[hot]), "hot_full_se_e": float(se[hot]),
            "hot_rel_diff": float(fast[hot] / mean[hot] - 1), "hot_z": float(z[hot]), "bright_pixels": int(bright.sum()),
            "bright_rms_rel_diff": float(np.sqrt(np.mean(((fast - mean) / mean)[bright] ** 2))),
            "bright_rms_rel_se": float(np.sqrt(np.mean((se / mean)[bright] ** 2)))}
