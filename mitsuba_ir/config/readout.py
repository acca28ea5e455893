"""The focal-plane array's readout as a buyer's data sheet states it: the ADC, the fixed-pattern flaws, the
calibration -- and the named camera presets (data: the command line and a sweep read their names without loading
the physics).

A :class:`ReadoutSpec` with every field at its default is the thesis' ideal array: no ADC (the camera's frames stay
in electrons), no fixed pattern, no calibration. ``camera/readout.py`` turns a spec into the seeded per-pixel maps
and the digitisation; ``camera/nuc.py`` calibrates with it; ``analysis/characterize.py`` measures it back by the
EMVA 1288 method.

Units: electrons [e-], digital numbers [DN], microvolts per electron [uV/e-], volts [V], kelvin [K], percent [%].
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

#: the tap points at which the camera writes its ``frame`` channel (STK EOIR's *processing levels*)
OUTPUT_LEVELS = ("radiance", "electrons", "dn", "display")


@dataclass(frozen=True, kw_only=True)
class ReadoutSpec:
    """The readout of the focal-plane array (defaults: the thesis' ideal array).

    Attributes
    ----------
    adc_bits : int, optional
        The ADC's resolution [bits], 1..32; None: no ADC (frames in electrons).
    conversion_gain_uv_per_e : float
        The sense node's conversion gain [uV/e-].
    adc_full_scale_v : float, optional
        The ADC's input range [V]; None: the full well at full scale (full well x conversion gain).
    adc_offset_dn : float
        The black level (pedestal) added before quantisation [DN].
    nonlinearity_percent : float
        The response's quadratic non-linearity at the full well [%]: e_out = e (1 + beta e / full well),
        beta = nonlinearity_percent / 100.
    nonlinearity_spread_percent : float
        Its pixel-to-pixel spread (1-sigma) [%]: what a two-point correction cannot remove (its residual is zero at
        the two calibration temperatures, :mod:`mitsuba_ir.camera.nuc`).
    prnu_percent : float
        Photo-response non-uniformity: the pixels' gain spread (1-sigma) [%].
    dsnu_e : float
        Dark-signal non-uniformity: the pixels' offset spread (1-sigma) [e-].
    column_offset_e, row_offset_e : float
        Column and row offset spreads (1-sigma) [e-] (the readout's column amplifiers, row drivers).
    dead_pixel_rate : float
        Fraction of pixels that do not respond (read the black level) [1], in [0, 1].
    hot_pixel_rate : float
        Fraction of pixels that read full scale whatever the scene [1], in [0, 1].
    stuck_pixel_rate : float
        Fraction of pixels stuck at one code whatever the scene (each its own, drawn uniformly over the ADC's
        range from the fixed pattern's seed) [1], in [0, 1].
    fpn_seed : int
        The seed of the fixed pattern (one camera: the same maps in every frame and run).
    defects : tuple of (int, int, str)
        Listed defective pixels (row, column, ``dead``, ``hot`` or ``stuck``; 0-based), on top of the rates' (a
        camera's measured defect map: ``--defect-map``).
    nuc_temperatures_k : tuple of float, optional
        (T1, T2) [K] of the two uniform blackbody views of a two-point non-uniformity correction; None: no NUC.
    nuc_frames : int
        Frames averaged per calibration view.
    source : str
        Where the numbers come from (a preset's citation).
    """

    adc_bits: int | None = None
    conversion_gain_uv_per_e: float = 1.0
    adc_full_scale_v: float | None = None
    adc_offset_dn: float = 0.0
    nonlinearity_percent: float = 0.0
    nonlinearity_spread_percent: float = 0.0
    prnu_percent: float = 0.0
    dsnu_e: float = 0.0
    column_offset_e: float = 0.0
    row_offset_e: float = 0.0
    dead_pixel_rate: float = 0.0
    hot_pixel_rate: float = 0.0
    stuck_pixel_rate: float = 0.0
    fpn_seed: int = 1
    defects: tuple = ()
    nuc_temperatures_k: tuple | None = None
    nuc_frames: int = 16
    source: str = "the thesis' ideal array"

    def __post_init__(self):
        check_readout(self)

    @property
    def ideal(self) -> bool:
        """No ADC, no fixed pattern, no calibration: the thesis' array."""
        return self == ReadoutSpec(source=self.source)

    @property
    def has_fixed_pattern(self) -> bool:
        """Any per-pixel flaw (gain, offset, non-linearity spread, defects)."""
        return any(getattr(self, n) for n in ("prnu_percent", "dsnu_e", "column_offset_e", "row_offset_e",
                                              "dead_pixel_rate", "hot_pixel_rate", "stuck_pixel_rate",
                                              "nonlinearity_spread_percent", "defects"))

    def with_values(self, **values) -> ReadoutSpec:
        """This spec with some fields replaced (None values keep this spec's).

        Parameters
        ----------
        **values
            Field names and values (a command line's options).

        Returns
        -------
        ReadoutSpec
        """
        known = {f.name for f in fields(self)}
        bad = sorted(set(values) - known)
        if bad:
            raise ValueError(f"unknown readout parameter(s) {', '.join(bad)}; known: {', '.join(sorted(known))}")
        given = {k: v for k, v in values.items() if v is not None}
        return ReadoutSpec(**{**{f.name: getattr(self, f.name) for f in fields(self)}, **given})

    def as_attrs(self) -> dict:
        """The spec as header attributes: every field that is set (numbers as floats, tuples as text).

        Returns
        -------
        dict of str to float or str
        """
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None or f.name == "defects" and not v:
                continue
            if f.name == "defects":
                out["defects_listed"] = float(len(v))
                continue
            out[f.name] = ",".join(f"{x:g}" for x in v) if isinstance(v, tuple) else (v if isinstance(v, str)
                                                                                      else float(v))
        return out


#: the kinds of a listed defect: no response (the black level), full scale whatever the scene, one code whatever the
#: scene (the pixel's own, drawn from the fixed pattern's seed)
DEFECT_KINDS = ("dead", "hot", "stuck")


def _finite_at_least(name: str, v, lo: float, unit: str) -> None:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < lo:
        raise ValueError(f"readout {name} must be a finite number >= {lo:g} {unit}, got {v!r}")


def check_readout(spec: ReadoutSpec) -> None:
    """Refuse, in one line naming the field, a readout that cannot be built.

    Parameters
    ----------
    spec : ReadoutSpec
        The readout.
    """
    b = spec.adc_bits
    if b is not None and (isinstance(b, bool) or not isinstance(b, int) or not 1 <= b <= 32):
        raise ValueError(f"readout adc_bits must be an integer in 1..32, got {b!r}")
    _finite_at_least("conversion_gain_uv_per_e", spec.conversion_gain_uv_per_e, 0.0, "uV/e-")
    if not spec.conversion_gain_uv_per_e > 0:
        raise ValueError(f"readout conversion_gain_uv_per_e must be > 0 uV/e-, got {spec.conversion_gain_uv_per_e}")
    if spec.adc_full_scale_v is not None:
        _finite_at_least("adc_full_scale_v", spec.adc_full_scale_v, 0.0, "V")
        if not spec.adc_full_scale_v > 0:
            raise ValueError(f"readout adc_full_scale_v must be > 0 V, got {spec.adc_full_scale_v}")
    _finite_at_least("adc_offset_dn", spec.adc_offset_dn, 0.0, "DN")
    if b is not None and spec.adc_offset_dn > 2 ** b - 1:
        raise ValueError(f"readout adc_offset_dn {spec.adc_offset_dn:g} DN is above the {b}-bit full scale")
    _finite_at_least("nonlinearity_percent", spec.nonlinearity_percent, -50.0, "%")
    if abs(spec.nonlinearity_percent) >= 50:
        raise ValueError(f"readout nonlinearity_percent must be within +-50 %, got {spec.nonlinearity_percent}")
    for name, unit in (("nonlinearity_spread_percent", "%"), ("prnu_percent", "%"), ("dsnu_e", "e-"),
                       ("column_offset_e", "e-"), ("row_offset_e", "e-")):
        _finite_at_least(name, getattr(spec, name), 0.0, unit)
    if spec.prnu_percent >= 50:
        raise ValueError(f"readout prnu_percent must be < 50 %, got {spec.prnu_percent}")
    for name in ("dead_pixel_rate", "hot_pixel_rate", "stuck_pixel_rate"):
        v = getattr(spec, name)
        _finite_at_least(name, v, 0.0, "")
        if v > 1:
            raise ValueError(f"readout {name} must be in [0, 1], got {v}")
    if spec.dead_pixel_rate + spec.hot_pixel_rate + spec.stuck_pixel_rate > 1:
        raise ValueError("readout dead_pixel_rate + hot_pixel_rate + stuck_pixel_rate must be at most 1")
    if isinstance(spec.fpn_seed, bool) or not isinstance(spec.fpn_seed, int) or spec.fpn_seed < 0:
        raise ValueError(f"readout fpn_seed must be an integer >= 0, got {spec.fpn_seed!r}")
    for d in spec.defects:
        if not (isinstance(d, tuple) and len(d) == 3 and all(isinstance(x, int) and not isinstance(x, bool) and x >= 0
                                                              for x in d[:2]) and d[2] in DEFECT_KINDS):
            raise ValueError(f"readout defects: each must be (row >= 0, column >= 0, one of {', '.join(DEFECT_KINDS)}), "
                             f"got {d!r}")
    t = spec.nuc_temperatures_k
    if t is not None:
        if len(t) != 2 or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                                  and x > 0 for x in t):
            raise ValueError(f"readout nuc_temperatures_k must be two finite temperatures > 0 K, got {t!r}")
        if abs(t[0] - t[1]) < 1e-6 * max(t):
            raise ValueError(f"readout nuc_temperatures_k: the two temperatures must differ (T1 = T2 = {t[0]:g} K "
                             "calibrates nothing)")
    n = spec.nuc_frames
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"readout nuc_frames must be an integer >= 1, got {n!r}")
    if t is not None and spec.adc_bits is None:
        raise ValueError("readout nuc_temperatures_k needs an ADC (adc_bits): a NUC corrects digital numbers")


def parse_temperatures(text: str) -> tuple[float, float]:
    """``"T1,T2"`` (kelvin) as a pair; ValueError naming what is wrong.

    Parameters
    ----------
    text : str
        Two temperatures [K], comma-separated.

    Returns
    -------
    tuple of float
        (T1, T2) [K].
    """
    parts = [p.strip() for p in str(text).split(",")]
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        raise ValueError(f"--nuc takes two temperatures in kelvin, T1,T2 (e.g. 290,330), got {text!r}") from None
    if len(vals) != 2:
        raise ValueError(f"--nuc takes two temperatures in kelvin, T1,T2 (e.g. 290,330), got {text!r}")
    return vals


@dataclass(frozen=True)
class CameraPreset:
    """A named camera: its readout and the scenario fields it changes.

    Attributes
    ----------
    name : str
        The preset's name (``--preset NAME``).
    description : str
        One line.
    readout : ReadoutSpec
        The readout (with its ``source``).
    scenario : dict
        Scenario fields the preset sets (name -> value, in the fields' units).
    sources : tuple of str
        Where each number comes from.
    """

    name: str
    description: str
    readout: ReadoutSpec
    scenario: dict = field(default_factory=dict)
    sources: tuple = ()


_TYPICAL = ("Konnik & Welsh (2014), 'High-level numerical simulations of noise in CCD and CMOS photosensors: review "
            "and tutorial', arXiv:1412.4031: PRNU factor typically 1-2 %, dark FPN 10-40 % of the dark signal")
_ADC = "FLIR A6700sc / Tau 2 data sheets: 14-bit digital output"
_OPER = "cooled InSb and HgCdTe camera data sheets: operability > 99.5 % (defective pixels < 0.5 %)"
_OFFSET = ("raw infrared FPAs' offset spread before correction: of the order of a per cent of the full well "
           "(Schulz & Caldwell 1995, below): 0.5 % here, the column offsets half that")
_NUC = "two-point NUC at two blackbody temperatures bracketing the scene (Schulz & Caldwell, Infrared Phys. Technol. " \
       "36 (1995) 763-777)"
_WELL = ("the well sized to the scene, as a camera's integration capacitor is chosen: the MWIR hot spot of the default "
         "engagement (3.6e6 e- at 1 ms, F/10) at 73 % of a 5e6 e- well; the LWIR keeps the thesis' 2e7 e- (its hot "
         "spot 5.6e6 e-, the 290 K sky 4e6 e-)")
_ROIC = "a hybrid array's readout integrated circuit reads each pixel in place: no CCD charge transfer (cte 1)"

#: the registered camera presets (``--preset``): ``ideal`` is the thesis' array, the others realistic cameras
PRESETS = {
    "ideal": CameraPreset("ideal", "the thesis' ideal array: electrons out, no fixed pattern, no ADC",
                          ReadoutSpec(), {}, ("Orth (2007), Table 4.1",)),
    "mwir_insb_14bit": CameraPreset(
        "mwir_insb_14bit", "a cooled InSb MWIR camera: 5e6 e- well at the 14-bit full scale, 1.5 % PRNU, offsets "
        "0.5 % and column offsets 0.25 % of the well, 0.1 % dead and 0.02 % hot pixels, two-point NUC at 290 K and "
        "500 K",
        ReadoutSpec(adc_bits=14, conversion_gain_uv_per_e=0.4, adc_offset_dn=512.0, nonlinearity_percent=1.0,
                    nonlinearity_spread_percent=0.3, prnu_percent=1.5, dsnu_e=2.5e4, column_offset_e=1.25e4,
                    dead_pixel_rate=1e-3, hot_pixel_rate=2e-4, nuc_temperatures_k=(290.0, 500.0),
                    source="preset mwir_insb_14bit"),
        {"full_well_e": 5.0e6, "cte": 1.0}, (_ADC, _TYPICAL, _OFFSET, _OPER, _NUC, _WELL, _ROIC)),
    "lwir_mct_14bit": CameraPreset(
        "lwir_mct_14bit", "a cooled HgCdTe LWIR camera: the thesis' 2e7 e- well at the 14-bit full scale, 3 % PRNU "
        "(the alloy's cutoff spread), offsets 0.5 % and column offsets 0.25 % of the well, 0.3 % dead and 0.05 % hot "
        "pixels, two-point NUC at 290 K and 330 K",
        ReadoutSpec(adc_bits=14, conversion_gain_uv_per_e=0.1, adc_offset_dn=512.0, nonlinearity_percent=1.5,
                    nonlinearity_spread_percent=0.5, prnu_percent=3.0, dsnu_e=1.0e5, column_offset_e=5.0e4,
                    dead_pixel_rate=3e-3, hot_pixel_rate=5e-4, nuc_temperatures_k=(290.0, 330.0),
                    source="preset lwir_mct_14bit"),
        {"cte": 1.0}, (_ADC, _TYPICAL, _OFFSET, _OPER, _NUC, _WELL, _ROIC)),
}


def preset(name: str) -> CameraPreset:
    """A registered preset by name (case-insensitive); ValueError naming the choices.

    Parameters
    ----------
    name : str
        The preset's name.

    Returns
    -------
    CameraPreset
    """
    key = str(name).lower()
    if key not in PRESETS:
        raise ValueError(f"unknown camera preset {name!r}; choose one of {', '.join(PRESETS)}")
    return PRESETS[key]


#: the readout fields a sweep's grid or a sequence spec may set on top of a real camera's preset, with their CF
#: units and long names
READOUT_FIELDS = {"adc_bits": ("1", "ADC resolution [bits]"),
                  "conversion_gain_uv_per_e": ("uV", "sense-node conversion gain per electron"),
                  "adc_offset_dn": ("1", "the ADC's black level (digital numbers)"),
                  "prnu_percent": ("percent", "photo-response non-uniformity (1 sigma)"),
                  "dsnu_e": ("count", "dark-signal non-uniformity (1 sigma, electrons)"),
                  "column_offset_e": ("count", "column offset spread (1 sigma, electrons)"),
                  "row_offset_e": ("count", "row offset spread (1 sigma, electrons)"),
                  "dead_pixel_rate": ("1", "fraction of dead pixels"),
                  "hot_pixel_rate": ("1", "fraction of hot pixels"),
                  "stuck_pixel_rate": ("1", "fraction of pixels stuck at one code"),
                  "nonlinearity_percent": ("percent", "quadratic non-linearity at the full well"),
                  "nonlinearity_spread_percent": ("percent", "pixel spread of the non-linearity (1 sigma)"),
                  "fpn_seed": ("1", "the fixed pattern's seed (another array of the make)")}

#: the integer ones among them (a spec's number rounded)
INT_READOUT_FIELDS = ("adc_bits", "fpn_seed")


def with_readout_fields(spec: ReadoutSpec, values: dict) -> ReadoutSpec:
    """``spec`` with some of :data:`READOUT_FIELDS` replaced (a sweep task's or a sequence spec's values; the
    integer fields rounded), validated as every ReadoutSpec is.

    Parameters
    ----------
    spec : ReadoutSpec
        The preset's readout.
    values : dict
        Field names (of :data:`READOUT_FIELDS`) and values.

    Returns
    -------
    ReadoutSpec

    Raises
    ------
    ValueError
        A name not among :data:`READOUT_FIELDS`, or a bad value (naming it).
    """
    bad = sorted(set(values) - set(READOUT_FIELDS))
    if bad:
        raise ValueError(f"readout field(s) {', '.join(bad)} cannot be set here; these can: {', '.join(READOUT_FIELDS)}")
    return spec.with_values(**{k: (int(round(v)) if k in INT_READOUT_FIELDS else float(v)) for k, v in values.items()})


def real_camera(name: str) -> CameraPreset:
    """A registered camera preset with an ADC and a NUC: the cameras whose codes a retrieval, a sequence or a sweep
    converts back to electrons (:mod:`mitsuba_ir.camera.radiometric`).

    Parameters
    ----------
    name : str
        The preset's name.

    Returns
    -------
    CameraPreset

    Raises
    ------
    ValueError
        An unknown name, or a preset without an ADC and a NUC (naming it).
    """
    p = preset(name)
    if p.readout.adc_bits is None or p.readout.nuc_temperatures_k is None:
        raise ValueError(f"{p.name} has no ADC and NUC (a real camera's preset)")
    return p
