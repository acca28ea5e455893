"""The render header: the typed contract between the render and every later stage.

A render writes it into its spectral EXR as ``mitsubaIR.*`` attributes (:meth:`RenderHeader.to_attrs`); the camera,
the named pixels, the study, the retrievals and the command line read it back with :meth:`RenderHeader.from_attrs`,
which validates what they rely on and names the attribute that is wrong.  Field names carry their SI unit; the
attribute names (camelCase, unit suffix) are those of the files written so far, so old renders read unchanged.

Required (the camera cannot work without them): ``oversampling``, ``image_plane_pixel_m``, ``range_m``,
``bin_edges_nm``.  Everything else is optional: a synthetic image (tests, user code) may carry only those four.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

PREFIX = "mitsubaIR."
#: the header schema's version (``mitsubaIR.headerVersion``): 1 = the attributes below
VERSION = 1


class HeaderError(ValueError):
    """A render header that lacks an attribute a stage needs, or holds an impossible value (one line)."""


def _f(name):  # metadata of a field: its attribute name and kind
    return {"attr": name}


@dataclass(frozen=True)
class RenderHeader:
    """What a render records about itself (units in the names; wavelengths of the bin edges in nm, Mitsuba's unit,
    as the EXR layout writes them)."""

    # --- required by the camera
    oversampling: float = field(metadata=_f("oversampling"))  # render pixels per FPA pixel (per side)
    image_plane_pixel_m: float = field(metadata=_f("imagePlanePixel_m"))  # render pixel on the image plane [m]
    range_m: float = field(metadata=_f("range_m"))  # observer-target distance [m]
    bin_edges_nm: tuple = field(metadata=_f("binEdges_nm"))  # K + 1 increasing bin edges [nm]
    # --- optional
    band: str | None = field(default=None, metadata=_f("band"))  # "mwir" / "lwir"
    band_lo_m: float | None = field(default=None, metadata=_f("bandLo_m"))
    band_hi_m: float | None = field(default=None, metadata=_f("bandHi_m"))
    bins: int | None = field(default=None, metadata=_f("bins"))
    bin_response: str | None = field(default=None, metadata=_f("binResponse"))
    focal_length_m: float | None = field(default=None, metadata=_f("focalLength_m"))
    fpa_pixel_pitch_m: float | None = field(default=None, metadata=_f("fpaPixelPitch_m"))
    fpa_pixels: int | None = field(default=None, metadata=_f("fpaPixels"))
    object_plane_pixel_m: float | None = field(default=None, metadata=_f("objectPlanePixel_m"))
    spp: int | None = field(default=None, metadata=_f("spp"))
    variant: str | None = field(default=None, metadata=_f("variant"))
    pass_spp: str | None = field(default=None, metadata=_f("passSpp"))
    diffuse_layer: str | None = field(default=None, metadata=_f("diffuseLayer"))
    specular_layer: str | None = field(default=None, metadata=_f("specularLayer"))
    tau_atm: tuple | None = field(default=None, metadata=_f("tauAtm"))  # per bin, dimensionless
    # per bin [W/(m^2 sr nm)]: along the path to the target, and to space behind it
    path_radiance_target: tuple | None = field(default=None, metadata=_f("pathRadianceTarget_W_m-2_sr-1_nm-1"))
    path_radiance_space: tuple | None = field(default=None, metadata=_f("pathRadianceSpace_W_m-2_sr-1_nm-1"))
    atmosphere: str | None = field(default=None, metadata=_f("atmosphere"))
    # the sun of the scene (its directional emitter): per bin, the direct irradiance at the target on a surface
    # facing it [W/(m^2 nm)], and its direction in the scene's frame (zenith from +Z, azimuth from +Y towards +X)
    solar_irradiance: tuple | None = field(default=None, metadata=_f("solarIrradiance_W_m-2_nm-1"))
    sun: str | None = field(default=None, metadata=_f("sun"))
    scene: str | None = field(default=None, metadata=_f("scene"))
    defines: str | None = field(default=None, metadata=_f("defines"))  # "name=value;..." (the render's -D)
    layers: str | None = field(default=None, metadata=_f("layers"))
    passes: str | None = field(default=None, metadata=_f("passes"))
    crop: tuple | None = field(default=None, metadata=_f("crop"))  # (x0, y0, w, h) render pixels
    # continuous film (x, y) [render pixels from the top-left corner] of the scene's named points
    hotspot_film_px: tuple | None = field(default=None, metadata=_f("hotspotFilm_px"))
    body_film_px: tuple | None = field(default=None, metadata=_f("bodyFilm_px"))
    body_meaning: str | None = field(default=None, metadata=_f("bodyMeaning"))
    sampler: str | None = field(default=None, metadata=_f("sampler"))
    # provenance (mitsuba_ir.io.provenance): what made the file, when, where, with which command
    software: str | None = field(default=None, metadata=_f("software"))
    created_utc: str | None = field(default=None, metadata=_f("createdUtc"))
    command: str | None = field(default=None, metadata=_f("command"))
    host_cpu: str | None = field(default=None, metadata=_f("hostCpu"))
    version: int = field(default=VERSION, metadata=_f("headerVersion"))

    # ------------------------------------------------------------------ derived
    @property
    def bin_widths_nm(self) -> np.ndarray:
        """(K,) bin widths [nm]."""
        return np.diff(np.asarray(self.bin_edges_nm, float))

    @property
    def band_m(self) -> tuple:
        """(lo, hi) [m]: the render's band, or its bins' span where the header names none."""
        edges = np.asarray(self.bin_edges_nm, float) * 1e-9
        return (float(self.band_lo_m if self.band_lo_m is not None else edges[0]),
                float(self.band_hi_m if self.band_hi_m is not None else edges[-1]))

    @property
    def defines_dict(self) -> dict:
        """The render's -D values as {name: string}."""
        return dict(kv.split("=", 1) for kv in str(self.defines or "").split(";") if "=" in kv)

    # ------------------------------------------------------------------ attributes
    @staticmethod
    def attribute(name: str) -> str:
        """The EXR attribute of a field (``"range_m"`` -> ``"mitsubaIR.range_m"``).

        Parameters
        ----------
        name : str
            A field's name.

        Returns
        -------
        str
            Its EXR attribute.
        """
        return PREFIX + _ATTR[name]

    def to_attrs(self) -> dict:
        """``mitsubaIR.*`` attributes of the fields that are set (lists for the per-bin values).

        Returns
        -------
        dict
            The attributes (per-bin values as lists, in the fields' units).
        """
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is not None:
                out[PREFIX + f.metadata["attr"]] = list(v) if isinstance(v, tuple) else v
        return out

    @classmethod
    def from_attrs(cls, attrs: dict) -> RenderHeader:
        """Read and validate a header: the four required attributes present, finite and > 0; the bin edges
        increasing; per-bin vectors of K values, finite; K + 1 edges for ``bins`` bins.  Raises
        :class:`HeaderError` naming the attribute.

        Parameters
        ----------
        attrs : dict
            EXR attributes.

        Returns
        -------
        RenderHeader
        """
        need = [PREFIX + _ATTR[n] for n in _REQUIRED]
        miss = [k for k in need if k not in attrs]
        if miss:
            raise HeaderError(f"spectral EXR lacks the header attributes {miss}; render it with mitsuba-ir render")
        kw = {}
        for f in dataclasses.fields(cls):
            key = PREFIX + f.metadata["attr"]
            if key not in attrs:
                continue
            v = attrs[key]
            if f.name == "crop":
                v = tuple(int(x) for x in np.atleast_1d(np.asarray(v, float)))
            elif f.name in _VECTORS:
                v = tuple(float(x) for x in np.atleast_1d(np.asarray(v, float)))
            elif f.name in _INTS:
                v = int(v)
            elif f.name in _FLOATS:
                v = float(v)
            else:
                v = str(v)
            kw[f.name] = v
        for n in _REQUIRED:
            v = np.asarray(kw[n], float)
            if not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise HeaderError(f"spectral EXR header {cls.attribute(n)} = {attrs[PREFIX + _ATTR[n]]} must be "
                                  "finite and > 0")
        edges = np.asarray(kw["bin_edges_nm"], float)
        if len(edges) < 2 or not np.all(np.diff(edges) > 0):
            raise HeaderError(f"spectral EXR header {cls.attribute('bin_edges_nm')} must increase")
        k = len(edges) - 1
        if kw.get("bins") is not None and kw["bins"] != k:
            raise HeaderError(f"spectral EXR header {cls.attribute('bins')} = {kw['bins']} but "
                              f"{cls.attribute('bin_edges_nm')} has {len(edges)} edges")
        for n in ("tau_atm", "path_radiance_target", "path_radiance_space", "solar_irradiance"):
            if kw.get(n) is not None:
                v = kw[n]
                if len(v) != k or not all(math.isfinite(x) for x in v):
                    raise HeaderError(f"spectral EXR header {cls.attribute(n)} must hold {k} finite values")
        return cls(**kw)


_ATTR = {f.name: f.metadata["attr"] for f in dataclasses.fields(RenderHeader)}
_REQUIRED = ("oversampling", "image_plane_pixel_m", "range_m", "bin_edges_nm")
_VECTORS = {"bin_edges_nm", "tau_atm", "path_radiance_target", "path_radiance_space", "crop", "hotspot_film_px",
            "body_film_px", "solar_irradiance"}
_INTS = {"bins", "fpa_pixels", "spp", "version"}
_FLOATS = {"oversampling", "image_plane_pixel_m", "range_m", "band_lo_m", "band_hi_m", "focal_length_m",
           "fpa_pixel_pitch_m", "object_plane_pixel_m"}


@dataclass(frozen=True)
class CameraHeader:
    """What a camera result says about itself, typed: written into the camera EXR (and a sequence's frame EXRs) as
    ``mitsubaIR.<field>`` and read back by :meth:`from_attrs`. SI units: seconds, metres, electrons (``_e``),
    electrons per second (``_e_s``). ``band``, ``detector`` and ``integration_time_s`` are always set; the rest
    where the writer knows them (a full frame: the detector's cutoff, the FPA alignment, the image distance, the
    dark current, the full well, the saturated pixels; a sequence frame: its time and index, its window's origin;
    a real array's: the ``output_level`` of the ``frame`` channel, the ADC's bits and system gain [DN/e-], every
    readout parameter as ``name=value;...`` text, the NUC's temperatures [K] and its bad pixels; a moving line of
    sight's ``motion`` as ``name=value;...`` text, its smear on the focal plane ``smear_m`` [m] and within-exposure
    jitter ``jitter_within_rad`` [rad]; a moving sequence's frame: its engagement ``range_m`` [m], ``elevation_deg`` and
    ``aspect_deg`` [deg] and the ``geometry_block`` whose render it is)."""

    band: str
    detector: str
    integration_time_s: float
    cutoff_m: float | None = None
    alignment: str | None = None
    s_img_m: float | None = None
    dark_current_e_s: float | None = None
    thesis_pixel_mtf: bool | None = None
    table_cutoffs: bool | None = None
    full_well_e: float | None = None
    saturated_pixels: int | None = None
    time_s: float | None = None
    frame_index: int | None = None
    window_row0: int | None = None
    window_col0: int | None = None
    units: str | None = None
    output_level: str | None = None
    adc_bits: int | None = None
    dn_per_e: float | None = None
    readout: str | None = None
    nuc_temperatures_k: str | None = None
    bad_pixels: int | None = None
    motion: str | None = None
    smear_m: float | None = None
    jitter_within_rad: float | None = None
    range_m: float | None = None
    elevation_deg: float | None = None
    aspect_deg: float | None = None
    geometry_block: int | None = None

    def as_dict(self) -> dict:
        """The fields that are set, by name (the camera result's attributes in an xarray Dataset).

        Returns
        -------
        dict
            Field name -> value (in the fields' units).
        """
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if getattr(self, f.name) is not None}

    def to_attrs(self) -> dict:
        """``mitsubaIR.<field>`` EXR attributes of the set fields: strings as they are, booleans as ``"True"`` /
        ``"False"``, numbers as floats (an EXR attribute holds a float32).

        Returns
        -------
        dict
            Attribute -> value.
        """
        return {PREFIX + k: (v if isinstance(v, str) else str(v) if isinstance(v, bool) else float(v))
                for k, v in self.as_dict().items()}

    @classmethod
    def from_attrs(cls, attrs: dict, where: str = "camera EXR") -> CameraHeader:
        """Read and validate: the three required attributes present, the integration time finite and > 0, every
        number finite. Raises :class:`HeaderError` naming ``where`` and the attribute.

        Parameters
        ----------
        attrs : dict
            EXR attributes.
        where : str
            The file, for the messages.

        Returns
        -------
        CameraHeader
        """
        kw = {}
        for f in dataclasses.fields(cls):
            key = PREFIX + f.name
            if key not in attrs:
                if f.default is dataclasses.MISSING:
                    raise HeaderError(f"{where}: no {key} in its header (write it with `mitsuba-ir camera`)")
                continue
            v, kind = attrs[key], str(f.type)
            if "bool" in kind:
                v = str(v) == "True"
            elif "int" in kind:
                v = int(round(float(v)))
            elif "float" in kind:
                v = float(v)
                if not math.isfinite(v):
                    raise HeaderError(f"{where}: {key} = {v} must be finite")
            else:
                v = str(v)
            kw[f.name] = v
        if not kw["integration_time_s"] > 0:
            raise HeaderError(f"{where}: {PREFIX}integration_time_s = {kw['integration_time_s']} must be > 0 s")
        return cls(**kw)
