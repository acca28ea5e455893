"""The real array's command-line options, shared by ``camera``, ``simulate`` and ``characterize``: a camera preset
and the readout parameters that override it, checked before any work (one line, exit 2)."""
from __future__ import annotations

import dataclasses
import re

import typer

from mitsuba_ir.cli.app import CliError
from mitsuba_ir.cli.choices import Agc, OutputLevel, Preset, value
from mitsuba_ir.config.readout import INT_READOUT_FIELDS, READOUT_FIELDS, parse_temperatures, with_readout_fields
from mitsuba_ir.config.readout import preset as named
from mitsuba_ir.io.defect_map import read_defect_map

#: one definition of each option (typer reads an option's declaration; the commands share them)
PRESET = typer.Option(Preset.ideal, "--preset", case_sensitive=False,
                      help="camera preset: ideal (the thesis' array, electrons out), mwir_insb_14bit, lwir_mct_14bit "
                           "(a real array: 14-bit ADC, fixed pattern, defects, two-point NUC; sources in "
                           "docs/real_camera.md); the options below override it")
ADC_BITS = typer.Option(None, "--adc-bits", help="ADC resolution [bits], 1-32")
CONVERSION_GAIN = typer.Option(None, "--conversion-gain-uv-per-e", help="sense-node conversion gain [uV/e-]")
PRNU = typer.Option(None, "--prnu-percent", help="photo-response non-uniformity, the gain spread (1 sigma) [%]")
DSNU = typer.Option(None, "--dsnu-e", help="dark-signal non-uniformity, the offset spread (1 sigma) [e-]")
DEAD = typer.Option(None, "--dead-pixel-rate", help="fraction of pixels that do not respond, in [0, 1]")
DEFECT_MAP = typer.Option(None, "--defect-map", help="a camera's defect map: CSV of row, col, kind (dead, hot or "
                                                     "stuck; 0-based FPA pixels), on top of the preset's rates")
READOUT = typer.Option(None, "--readout", help="more readout fields on top of the preset, FIELD=VALUE,... (e.g. "
                                               "hot_pixel_rate=1e-3,column_offset_e=200): "
                                               + ", ".join(READOUT_FIELDS))
NUC = typer.Option(None, "--nuc", help="two-point non-uniformity correction at blackbody temperatures T1,T2 [K] "
                                       "(e.g. 290,500); 'none' to switch off a preset's")
OUTPUT_LEVEL = typer.Option(OutputLevel.electrons, "--output-level", case_sensitive=False,
                            help="what the output's frame channel holds: radiance (apparent band radiance [W m-2 "
                                 "sr-1]), electrons, dn (integer codes, after the NUC), display (8-bit AGC)")
AGC = typer.Option(Agc.plateau, "--agc", case_sensitive=False,
                   help="display AGC: plateau (histogram equalisation) or linear (tail rejection)")


#: readout fields whose option is not the field's name
_OPTION = {"nuc_temperatures_k": "nuc"}


def camera_readout(preset, adc_bits, conversion_gain_uv_per_e, prnu_percent, dsnu_e, dead_pixel_rate, nuc,
                   output_level, defect_map=None, readout_fields=None) -> tuple:
    # size: one parameter per shared readout option
    """The readout and scenario fields the options ask for.

    Parameters
    ----------
    preset : str or Preset
        A registered camera preset.
    adc_bits : int, optional
        [bits].
    conversion_gain_uv_per_e : float, optional
        [uV/e-].
    prnu_percent : float, optional
        [%].
    dsnu_e : float, optional
        [e-].
    dead_pixel_rate : float, optional
        [1].
    nuc : str, optional
        ``T1,T2`` [K] or ``none``.
    output_level : str or OutputLevel
        The frame's tap point.
    defect_map : Path, optional
        A CSV of listed defects (:mod:`mitsuba_ir.io.defect_map`).
    readout_fields : str, optional
        ``--readout``: FIELD=VALUE,... of :data:`~mitsuba_ir.config.readout.READOUT_FIELDS`.

    Returns
    -------
    readout : ReadoutSpec or None
        None for the ideal array.
    scenario : dict
        The preset's scenario fields.
    """
    off = nuc is not None and str(nuc).strip().lower() == "none"
    try:
        p = named(value(preset))
        spec = p.readout.with_values(adc_bits=adc_bits, conversion_gain_uv_per_e=conversion_gain_uv_per_e,
                                     prnu_percent=prnu_percent, dsnu_e=dsnu_e, dead_pixel_rate=dead_pixel_rate,
                                     nuc_temperatures_k=parse_temperatures(nuc) if nuc is not None and not off
                                     else None,
                                     defects=_defects(defect_map))
        if off:
            spec = dataclasses.replace(spec, nuc_temperatures_k=None)
        given = {"adc_bits": adc_bits, "conversion_gain_uv_per_e": conversion_gain_uv_per_e,
                 "prnu_percent": prnu_percent, "dsnu_e": dsnu_e, "dead_pixel_rate": dead_pixel_rate}
        extra = parse_readout_fields(readout_fields)
        twice = sorted(k for k in extra if given.get(k) is not None)
        if twice:
            raise CliError(f"--readout sets {', '.join(twice)}, which its own option already sets: give it once")
        try:
            spec = with_readout_fields(spec, extra)
        except ValueError as exc:
            raise CliError(f"--readout {str(exc).removeprefix('readout ')}") from None
    except ValueError as exc:  # a readout field's message names the option that sets it
        raise CliError(re.sub(r"^readout (\w+)", lambda m: "--" + _OPTION.get(m.group(1), m.group(1).replace("_", "-")),
                              str(exc))) from None
    level = value(output_level)
    if spec.defects and spec.adc_bits is None:
        raise CliError("--defect-map needs an ADC (its dead pixels read the black level): give --adc-bits or a "
                       "camera --preset")
    if level in ("dn", "display") and spec.adc_bits is None:
        raise CliError(f"--output-level {level} needs an ADC: give --adc-bits or a camera --preset")
    return (None if spec.ideal else spec), dict(p.scenario)


def _defects(path) -> tuple | None:
    """The listed defects of ``--defect-map`` (None without one): CliError naming the file's problem."""
    if path is None:
        return None
    try:
        return read_defect_map(path)
    except ValueError as exc:
        raise CliError(f"--defect-map: {exc}") from None


def parse_readout_fields(text: str | None) -> dict:
    """``--readout FIELD=VALUE,...``: the fields (of :data:`~mitsuba_ir.config.readout.READOUT_FIELDS`) and their
    numbers; CliError naming a malformed item, an unknown field or a non-integer for an integer field.

    Parameters
    ----------
    text : str, optional
        The option's value.

    Returns
    -------
    dict of str to float or int
    """
    out = {}
    for item in ([] if text is None else [t for t in str(text).split(",") if t.strip()]):
        name, eq, val = item.partition("=")
        name, val = name.strip().lower(), val.strip()
        if not eq or not name or not val:
            raise CliError(f"--readout wants FIELD=VALUE items separated by commas, got {item!r}")
        if name not in READOUT_FIELDS:
            raise CliError(f"--readout: {name!r} is not a readout field; these are: {', '.join(READOUT_FIELDS)}")
        if name in out:
            raise CliError(f"--readout sets {name} twice")
        if name in INT_READOUT_FIELDS:
            if not re.fullmatch(r"[+-]?\d+", val):
                raise CliError(f"--readout {name} must be an integer, got {val!r}")
            out[name] = int(val)
        else:
            try:
                out[name] = float(val)
            except ValueError:
                raise CliError(f"--readout {name} must be a number, got {val!r}") from None
    return out
