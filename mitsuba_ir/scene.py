"""The DETEC engagement as Mitsuba XML scenes (thesis section 4.1, Table 4.1).

World frame (metres): target centred on the origin, axis +Z = zenith; the
observer lies towards -Y, below the target at the elevation angle el = 61.6 deg
(:attr:`Scenario.elevation_deg`), tracking it.  The camera is an orthographic
sensor looking along the line of sight: at 15.8 km the 1 m target subtends
6e-5 rad, so perspective differs from parallel projection by < 1e-4 of a
pixel's footprint while float32 keeps full precision near the origin.

One render pixel covers (IFOV x range) / oversampling metres at the target;
``film_size`` = ``fpa_pixels`` x oversampling.  Everything the renderer and the
camera need is stored as XML ``<default>`` values, so ``-D name=value`` on the
command line overrides it, and :func:`scene_info` reads it back.

Exposed defaults (all SI except where Mitsuba's units are named):
``peak_temperature``, ``body_temperature`` [K]; ``rho_spec``, ``rho_diff``,
``b``, ``e`` (dimensionless, eq. 3.8 closure eps = 1 - rho_spec - rho_diff);
``sigma`` [m]; ``spp``; ``max_depth``; ``film_size`` [render pixels];
``fpa_pixels``; ``range_m``; ``focal_length_m``; ``pixel_pitch_m``;
``band_lo_nm``, ``band_hi_nm`` [nm]; ``mesh`` (PLY file, relative to the scene); ``atmosphere`` (``maritime23`` or ``none``,
or a directory of CSV tables with ``atmosphere_tag``).
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import atmosphere as atm_mod
from .geometry import cylinder, segments_for_tolerance, write_ply
from .scenario import BANDS, DEFAULT, Scenario

SCENE_DIR = Path(__file__).resolve().parent.parent / "scenes"

#: Sky profile layout: the five incident-radiance profiles (0, 45, 90, 135, 180 deg) plus the
#: specular-angle profile (28.4 deg), interpolated linearly in zenith angle; sampling zones
#: border at the midpoints between profiles.
PROFILE_ZENITH_DEG = (0.0, 28.4, 45.0, 90.0, 135.0, 180.0)
DEFAULT_OVERSAMPLING = 4
DEFAULT_LENGTH_M = 3.0


class SceneError(ValueError):
    """Bad scene input (one line naming the problem)."""


def _fmt(x) -> str:
    return f"{x:.9g}"


@dataclass(frozen=True)
class DetecConfig:
    """Inputs to the generated scene.  Lengths in m, temperatures in K."""

    band: str = "mwir"
    scenario: Scenario = DEFAULT
    length_m: float = DEFAULT_LENGTH_M
    segments: int = 256
    oversampling: int = DEFAULT_OVERSAMPLING
    spp: int = 64
    aerosol: str = "maritime23"
    mesh_file: str = "data/missile.ply"


def _observer_dir(elevation_deg: float) -> np.ndarray:
    el = math.radians(elevation_deg)
    return np.array([0.0, -math.cos(el), -math.sin(el)])


def _sky_profiles(atm: atm_mod.Atmosphere, lo_m: float, hi_m: float):
    """(zenith angles, wavelengths [nm], per-nm radiance rows) restricted to the band plus
    one table point on each side."""
    lam = atm.wavelength_m
    i0 = max(int(np.searchsorted(lam, lo_m)) - 1, 0)
    i1 = min(int(np.searchsorted(lam, hi_m)) + 1, len(lam) - 1)
    sel = slice(i0, i1 + 1)
    zen = atm.incident_zenith_deg
    missing = [z for z in PROFILE_ZENITH_DEG if not any(abs(z - a) < 1e-6 for a in zen)]
    if missing:
        raise SceneError(f"atmosphere {atm.source} lacks incident profiles at {missing} deg")
    rows = [atm.incident[[abs(z - a) < 1e-6 for a in zen].index(True), sel] for z in PROFILE_ZENITH_DEG]
    return PROFILE_ZENITH_DEG, lam[sel] * 1e9, [atm_mod.per_nm(r) for r in rows]


def build_xml(cfg: DetecConfig = DetecConfig()) -> str:
    """The scene XML text for one band (``cfg.band`` = ``mwir`` or ``lwir``)."""
    if cfg.band not in BANDS:
        raise SceneError(f"band must be one of {sorted(BANDS)}, got {cfg.band!r}")
    sc, band = cfg.scenario, BANDS[cfg.band]
    atm = atm_mod.default(cfg.aerosol)
    zen, lam_nm, rows = _sky_profiles(atm, band.lo_m, band.hi_m)
    edges = [0.5 * (a + b) for a, b in zip(zen, zen[1:])]
    d_obs = _observer_dir(sc.elevation_deg)
    half_field = 0.5 * sc.fpa_pixels * sc.pixel_pitch_m / sc.focal_length_m * sc.target_distance_m
    cam = 10.0 * d_obs  # 10 m out along the line of sight (orthographic: distance irrelevant)
    r = sc.target_radius_m
    hs_c = (0.0, -r, 0.0)
    root = ET.Element("scene", version="3.0.0")
    ET.SubElement(root, "comment").text = None
    defaults = [
        ("peak_temperature", sc.peak_temperature_k), ("body_temperature", sc.body_temperature_k),
        ("sigma", sc.hotspot_sigma_m), ("rho_spec", sc.rho_spec), ("rho_diff", sc.rho_diff),
        ("b", 0.0), ("e", 0.0042), ("spp", cfg.spp), ("max_depth", 3),
        ("film_size", sc.fpa_pixels * cfg.oversampling), ("fpa_pixels", sc.fpa_pixels),
        ("range_m", sc.target_distance_m), ("focal_length_m", sc.focal_length_m),
        ("pixel_pitch_m", sc.pixel_pitch_m), ("elevation_deg", sc.elevation_deg),
        ("band", cfg.band), ("band_lo_nm", band.lo_m * 1e9), ("band_hi_nm", band.hi_m * 1e9),
        ("atmosphere", cfg.aerosol), ("mesh", cfg.mesh_file),
    ]
    root.remove(root[0])
    for k, v in defaults:
        ET.SubElement(root, "default", name=k, value=v if isinstance(v, str) else _fmt(v))

    integ = ET.SubElement(root, "integrator", type="path")
    ET.SubElement(integ, "integer", name="max_depth", value="$max_depth")
    ET.SubElement(integ, "boolean", name="hide_emitters", value="true")

    sensor = ET.SubElement(root, "sensor", type="orthographic", id="camera")
    tw = ET.SubElement(sensor, "transform", name="to_world")
    ET.SubElement(tw, "scale", x=_fmt(half_field), y=_fmt(half_field))
    ET.SubElement(tw, "lookat", origin=",".join(_fmt(x) for x in cam), target="0,0,0", up="0,0,1")
    ET.SubElement(sensor, "float", name="near_clip", value="1")
    ET.SubElement(sensor, "float", name="far_clip", value="100")
    smp = ET.SubElement(sensor, "sampler", type="independent")
    ET.SubElement(smp, "integer", name="sample_count", value="$spp")
    film = ET.SubElement(sensor, "film", type="specfilm")
    ET.SubElement(film, "integer", name="width", value="$film_size")
    ET.SubElement(film, "integer", name="height", value="$film_size")
    ET.SubElement(film, "rfilter", type="box")
    ch = ET.SubElement(film, "spectrum", type="regular", name="band")
    ET.SubElement(ch, "float", name="wavelength_min", value="$band_lo_nm")
    ET.SubElement(ch, "float", name="wavelength_max", value="$band_hi_nm")
    ET.SubElement(ch, "string", name="values", value="1, 1")

    sky = ET.SubElement(root, "emitter", type="banded_sky", id="sky")
    ET.SubElement(sky, "string", name="edges", value=", ".join(_fmt(e) for e in edges))
    ET.SubElement(sky, "boolean", name="interpolate", value="true")
    ET.SubElement(sky, "string", name="profile_zenith", value=", ".join(_fmt(z) for z in zen))
    for k, row in enumerate(rows):
        sp = ET.SubElement(sky, "spectrum", type="irregular", name=f"band_{k}")
        ET.SubElement(sp, "string", name="wavelengths", value=", ".join(_fmt(x) for x in lam_nm))
        ET.SubElement(sp, "string", name="values", value=", ".join(_fmt(x) for x in row))

    shape = ET.SubElement(root, "shape", type="ply", id="target")
    ET.SubElement(shape, "string", name="filename", value="$mesh")
    ET.SubElement(shape, "boolean", name="face_normals", value="false")
    bsdf = ET.SubElement(shape, "bsdf", type="sandford_robertson")
    em = ET.SubElement(shape, "emitter", type="thermal")
    for parent in (bsdf, em):
        ET.SubElement(parent, "float", name="specular_reflectivity", value="$rho_spec")
        ET.SubElement(parent, "float", name="diffuse_reflectivity", value="$rho_diff")
        ET.SubElement(parent, "float", name="b", value="$b")
    ET.SubElement(bsdf, "float", name="e", value="$e")
    ET.SubElement(em, "float", name="wavelength_min", value="$band_lo_nm")
    ET.SubElement(em, "float", name="wavelength_max", value="$band_hi_nm")
    tex = ET.SubElement(em, "texture", type="gaussian_hotspot", name="temperature")
    ET.SubElement(tex, "float", name="peak_temperature", value="$peak_temperature")
    ET.SubElement(tex, "float", name="body_temperature", value="$body_temperature")
    ET.SubElement(tex, "float", name="sigma", value="$sigma")
    ET.SubElement(tex, "point", name="center", value=",".join(_fmt(x) for x in hs_c))
    ET.SubElement(tex, "vector", name="normal", value="0,-1,0")
    ET.SubElement(tex, "boolean", name="one_sided", value="true")
    ET.indent(root)
    head = (f"<!-- mitsuba-ir DETEC engagement, {cfg.band.upper()} {band.lo_m * 1e6:g}-{band.hi_m * 1e6:g} um "
            f"(Orth 2007, section 4.1 / Table 4.1). Generated by mitsuba_ir.scene.write_scene_files();\n"
            f"     sky: LOWTRAN7 '{cfg.aerosol}' incident profiles at {', '.join(_fmt(z) for z in zen)} deg, "
            f"W/(m^2 sr nm). Target: {cfg.length_m:g} m x {2 * r:g} m cylinder, {cfg.segments} facets. -->\n")
    return head + ET.tostring(root, encoding="unicode") + "\n"


def write_scene_files(directory=SCENE_DIR, cfg: DetecConfig = DetecConfig()) -> list[Path]:
    """Write ``detec_mwir.xml``, ``detec_lwir.xml`` and the mesh ``data/missile.ply``."""
    d = Path(directory)
    sc = cfg.scenario
    n = max(cfg.segments, segments_for_tolerance(1e-4))
    mesh = cylinder(sc.target_radius_m, cfg.length_m, n, caps=True, phase_rad=-math.pi / 2 + math.pi / n)
    out = [write_ply(mesh, d / cfg.mesh_file)]
    for band in ("mwir", "lwir"):
        p = d / f"detec_{band}.xml"
        p.write_text(build_xml(DetecConfig(**{**cfg.__dict__, "band": band, "segments": n})))
        out.append(p)
    return out


# --------------------------------------------------------------------------- reading back
def read_defaults(xml_path) -> dict[str, str]:
    """The ``<default name value>`` pairs of a scene file (strings)."""
    try:
        root = ET.parse(xml_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise SceneError(f"{xml_path}: cannot read scene XML ({exc})") from None
    return {e.get("name"): e.get("value") for e in root.iter("default")}


@dataclass(frozen=True)
class SceneInfo:
    """What a render needs to know about a scene beyond Mitsuba's objects (SI)."""

    band: str
    lo_m: float
    hi_m: float
    film_size: int
    fpa_pixels: int
    oversampling: float  # render pixels per FPA pixel (film_size / fpa_pixels; < 1 only for quick tests)
    range_m: float
    focal_length_m: float
    pixel_pitch_m: float
    spp: int
    atmosphere: str
    atmosphere_tag: str  # file tag when ``atmosphere`` is a directory of CSV tables
    max_depth: int


def scene_info(xml_path, overrides: dict | None = None) -> SceneInfo:
    """Read the render metadata of a scene (defaults merged with ``-D`` overrides)."""
    d = {**read_defaults(xml_path), **(overrides or {})}

    def num(k, cast=float):
        if k not in d:
            raise SceneError(f"{xml_path}: scene has no <default name=\"{k}\"> (needed for rendering)")
        try:
            return cast(float(d[k])) if cast is int else cast(d[k])
        except ValueError:
            raise SceneError(f"{k}={d[k]!r} is not a number") from None

    fs, fp = num("film_size", int), num("fpa_pixels", int)
    if fs <= 0 or fp <= 0 or (fs % fp and fp % fs):
        raise SceneError(f"film_size ({fs}) must be a multiple or a divisor of fpa_pixels ({fp})")
    lo, hi = num("band_lo_nm") * 1e-9, num("band_hi_nm") * 1e-9
    if not 0 < lo < hi:
        raise SceneError(f"need 0 < band_lo_nm < band_hi_nm, got {lo * 1e9:g}, {hi * 1e9:g}")
    spp = num("spp", int)
    if spp < 1:
        raise SceneError(f"spp must be >= 1, got {spp}")
    return SceneInfo(band=d.get("band", "custom"), lo_m=lo, hi_m=hi, film_size=fs, fpa_pixels=fp,
                     oversampling=fs / fp, range_m=num("range_m"), focal_length_m=num("focal_length_m"),
                     pixel_pitch_m=num("pixel_pitch_m"), spp=spp, atmosphere=d.get("atmosphere", "maritime23"),
                     atmosphere_tag=d.get("atmosphere_tag", ""), max_depth=int(float(d.get("max_depth", 3))))
