"""``mitsuba-ir characterize``: the camera's array measured by the EMVA 1288 method on simulated dark and flat
frames (conversion gain, temporal dark noise, DSNU, PRNU, NETD against its analytic value, the NUC's residual)."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import typer
from rich.table import Table

from mitsuba_ir.cli import plans
from mitsuba_ir.cli import readout_options as R
from mitsuba_ir.cli.app import CliError, app, console, contract, err_console
from mitsuba_ir.cli.choices import Detector, Preset, value
from mitsuba_ir.config.scenario import CAMERA_INTEGRATION_TIME_S, DEFAULT


@app.command()
@contract(plans.characterize)
def characterize(out: Path = typer.Option(..., "-o", "--output", help="output folder (emva1288.json, ptc.png, "
                                              "residual_nonuniformity.png)"),
                 preset: Preset = R.PRESET, detector: Detector | None = typer.Option(
                     None, case_sensitive=False, help="focal-plane array (default: the preset's band's, insb for "
                                                      "mwir and ideal, hgcdte for lwir)"),
                 integration_time: float = typer.Option(CAMERA_INTEGRATION_TIME_S, help="integration time tau [s]"),
                 adc_bits: int | None = R.ADC_BITS, conversion_gain_uv_per_e: float | None = R.CONVERSION_GAIN,
                 prnu_percent: float | None = R.PRNU, dsnu_e: float | None = R.DSNU,
                 dead_pixel_rate: float | None = R.DEAD, nuc: str | None = R.NUC,
                 readout_fields: str | None = R.READOUT,
                 full_well: float | None = typer.Option(None, help="full-well capacity [e-] (default: the preset's)"),
                 netd_temperature: float = typer.Option(300.0, help="blackbody temperature of the NETD [K]"),
                 seed: int = typer.Option(0, help="seed of the simulated frames")) -> None:
    # size: a typer command: one parameter per command-line option
    """EMVA 1288 characterisation of the simulated camera: the values it was given against the values measured on
    its own frames."""
    from mitsuba_ir.analysis.characterize import camera_for  # lazy: loads NumPy; --help does not
    from mitsuba_ir.analysis.characterize import characterize as run  # lazy: loads NumPy; --help does not
    from mitsuba_ir.report.characterize import write_characterization  # lazy: loads NumPy; --help does not

    readout, fields = R.camera_readout(preset, adc_bits, conversion_gain_uv_per_e, prnu_percent, dsnu_e,
                                       dead_pixel_rate, nuc, "dn", None, readout_fields)
    if not (math.isfinite(integration_time) and integration_time > 0):
        raise CliError(f"--integration-time must be finite and > 0 s, got {integration_time}")
    for name, v in (("--full-well", full_well), ("--netd-temperature", netd_temperature)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise CliError(f"{name} must be finite and > 0, got {v}")
    sc = dataclasses.replace(DEFAULT, **fields, **({"full_well_e": full_well} if full_well is not None else {}))
    det = value(detector) or ("hgcdte" if "lwir" in value(preset) else "insb")
    camera = camera_for(det, integration_time, sc, readout)
    with err_console.status("EMVA 1288: dark and flat frames, photon transfer curve, NETD, NUC residual"):
        c = run(camera, netd_temperature_k=netd_temperature, seed=seed)
    c.settings["nuc_temperatures_k"] = list(readout.nuc_temperatures_k or ())
    files = write_characterization(out, c, value(preset))
    _print(c)
    console.print("wrote " + ", ".join(str(f) for f in files))


def _print(c) -> None:
    t = Table(title="EMVA 1288 on the simulated array: given vs measured (+- standard error)")
    for col in ("quantity", "given", "measured", "+-", "(m - g) / se"):
        t.add_column(col, justify="right")
    for k, unit in (("conversion_gain_e_per_dn", "e-/DN"), ("read_noise_e", "e-"), ("dsnu_e", "e-"),
                    ("prnu_percent", "%"), ("netd_k", "K")):
        g, m, se = c.given[k], c.measured[k], c.measured[k + "_se"]
        z = (m - g) / se if se and math.isfinite(se) else float("nan")
        t.add_row(f"{k} [{unit}]", f"{g:.5g}", f"{m:.5g}", f"{se:.2g}", f"{z:+.2f}")
    t.add_row("defective pixels", str(c.given["defective_pixels"]), str(c.measured["defective_pixels"]), "", "")
    console.print(t)
    if c.measured["read_noise_quantization_limited"]:
        console.print("note: the dark noise is below half a code: the read noise is not separable from the "
                      "quantisation (EMVA 1288) and reads low")
