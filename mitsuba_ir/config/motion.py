"""The line of sight's motion during a frame, as configuration (SI): a constant line-of-sight rate (the image smears
by rate x focal length x integration time), line-of-sight jitter as a one-sided power spectral density (the part
faster than the integration time blurs the frame, the slower part moves the image from frame to frame), and a
rolling shutter (a per-row read time: row r is exposed r x row time after row 0).  Used by the camera model
(:class:`mitsuba_ir.camera.model.CameraModel`); the physics in :mod:`mitsuba_ir.camera.temporal`.

Conventions: x runs along a row (columns increase), y down a column (rows increase); a rate is the angular rate of
the scene's image across the focal plane [rad/s]; the jitter PSD is per axis (the same on x and y), piecewise linear
between its nodes and zero outside them [rad^2/Hz]; the frame's time is the middle of its exposure (the middle
row's, with a rolling shutter), so a smear or a rolling shutter leaves the image's centre where it was."""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Motion:
    """Line-of-sight motion during a frame.

    Attributes
    ----------
    los_rate_rad_s : tuple of float
        (x, y) line-of-sight rate [rad s-1] (x along a row, y down a column).
    jitter_psd_hz : tuple of float or None
        Frequencies of the jitter PSD's nodes, increasing, >= 0 [Hz].
    jitter_psd_rad2_hz : tuple of float or None
        One-sided PSD per axis at those nodes, >= 0 [rad^2 Hz-1].
    row_time_s : float
        Rolling shutter: read time per row [s]; 0 for a global shutter.
    source : str
        Where the PSD came from (a file name; written into the camera header).
    """

    los_rate_rad_s: tuple = (0.0, 0.0)
    jitter_psd_hz: tuple | None = None
    jitter_psd_rad2_hz: tuple | None = None
    row_time_s: float = 0.0
    source: str = ""

    def __post_init__(self):
        r = tuple(float(v) for v in self.los_rate_rad_s)
        if len(r) != 2 or not all(math.isfinite(v) for v in r):
            raise ValueError(f"line-of-sight rate must be two finite numbers (x, y) [rad/s], got {self.los_rate_rad_s!r}")
        object.__setattr__(self, "los_rate_rad_s", r)
        if not (isinstance(self.row_time_s, (int, float)) and math.isfinite(self.row_time_s) and self.row_time_s >= 0):
            raise ValueError(f"rolling-shutter row time must be finite and >= 0 s, got {self.row_time_s!r}")
        f, s = self.jitter_psd_hz, self.jitter_psd_rad2_hz
        if (f is None) != (s is None):
            raise ValueError("a jitter PSD needs both its frequencies [Hz] and its values [rad^2/Hz]")
        if f is not None:
            f, s = tuple(float(v) for v in f), tuple(float(v) for v in s)
            if len(f) != len(s) or len(f) < 2:
                raise ValueError(f"a jitter PSD needs >= 2 nodes of (frequency, value), got {len(f)} and {len(s)}")
            if not all(math.isfinite(v) for v in f + s):
                raise ValueError("jitter PSD holds a non-finite value (NaN or inf)")
            if f[0] < 0 or any(b <= a for a, b in zip(f, f[1:])):
                raise ValueError("jitter PSD frequencies must be >= 0 Hz and strictly increasing")
            if any(v < 0 for v in s):
                raise ValueError("jitter PSD values must be >= 0 rad^2/Hz")
            object.__setattr__(self, "jitter_psd_hz", f)
            object.__setattr__(self, "jitter_psd_rad2_hz", s)

    @property
    def moves(self) -> bool:
        """Whether the line of sight moves at all (a rate or a jitter PSD with power)."""
        return any(self.los_rate_rad_s) or bool(self.jitter_psd_rad2_hz and any(self.jitter_psd_rad2_hz))

    @property
    def rolling(self) -> bool:
        """Whether a rolling shutter changes the frame (a row time and a rate)."""
        return self.row_time_s > 0 and any(self.los_rate_rad_s)

    def as_attrs(self) -> dict:
        """The motion as header attributes (scalars and strings).

        Returns
        -------
        dict
            ``los_rate_x_rad_s``, ``los_rate_y_rad_s`` [rad s-1], ``row_time_s`` [s], ``jitter_psd`` (its source or
            ``none``).
        """
        return {"los_rate_x_rad_s": self.los_rate_rad_s[0], "los_rate_y_rad_s": self.los_rate_rad_s[1],
                "row_time_s": float(self.row_time_s),
                "jitter_psd": (self.source or "given") if self.jitter_psd_hz is not None else "none"}
