"""The line of sight's motion as command-line options, shared by ``camera`` and ``simulate``: a rate, a jitter PSD
file, a rolling shutter's row time, checked before any work (one line, exit 2)."""
from __future__ import annotations

import math
from pathlib import Path

import typer

from mitsuba_ir.cli.app import CliError
from mitsuba_ir.config.motion import Motion
from mitsuba_ir.io.jitter_psd import read_jitter_psd

LOS_RATE = typer.Option(None, "--los-rate-urad-s", help="line-of-sight rate during the frame X,Y [urad/s] (x along "
                                                        "a row, y down a column): the image smears by rate x focal "
                                                        "length x integration time")
JITTER_PSD = typer.Option(None, "--jitter-psd", help="line-of-sight jitter PSD, a CSV of frequency_hz, "
                                                     "psd_rad2_per_hz (one-sided, per axis): the part faster than "
                                                     "the integration time blurs the frame")
ROW_TIME = typer.Option(None, "--row-time-us", help="rolling shutter: read time per row [us] (row r exposed r x "
                                                    "this after row 0; default: a global shutter)")


def camera_motion(los_rate_urad_s: str | None, jitter_psd: Path | None, row_time_us: float | None):
    """The :class:`~mitsuba_ir.config.motion.Motion` the options ask for (None: a still line of sight).

    Parameters
    ----------
    los_rate_urad_s : str, optional
        ``X,Y`` [urad s-1].
    jitter_psd : Path, optional
        The PSD's CSV file.
    row_time_us : float, optional
        Rolling shutter's row time [us].

    Returns
    -------
    Motion or None
    """
    if los_rate_urad_s is None and jitter_psd is None and row_time_us is None:
        return None
    rate = (0.0, 0.0)
    if los_rate_urad_s is not None:
        parts = [p.strip() for p in str(los_rate_urad_s).split(",")]
        try:
            rate = tuple(float(p) * 1e-6 for p in parts)
        except ValueError:
            raise CliError(f"--los-rate-urad-s must be two numbers X,Y [urad/s], got {los_rate_urad_s!r}") from None
        if len(rate) != 2 or not all(math.isfinite(v) for v in rate):
            raise CliError(f"--los-rate-urad-s must be two finite numbers X,Y [urad/s], got {los_rate_urad_s!r}")
    if row_time_us is not None and not (math.isfinite(row_time_us) and row_time_us >= 0):
        raise CliError(f"--row-time-us must be finite and >= 0 us, got {row_time_us}")
    f = s = None
    try:
        if jitter_psd is not None:
            f, s = read_jitter_psd(jitter_psd)
        return Motion(rate, f, s, (row_time_us or 0.0) * 1e-6, jitter_psd.name if jitter_psd is not None else "")
    except ValueError as exc:
        raise CliError(f"--jitter-psd: {exc}" if jitter_psd is not None and "PSD" in str(exc) else str(exc)) from None
