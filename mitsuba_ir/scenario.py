"""The default DETEC engagement scenario: thesis section 4.1 and Table 4.1, in SI units.

Every field is in SI units (metres, kelvin, seconds, farads, siemens, ohm m^2,
A/m^2); the comment after each gives the thesis' symbol.  This is the
embedded default that ``make demo`` and the scenes use.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Band:
    """A camera waveband: ``lo_m``..``hi_m`` [m] seen by ``detector``."""

    name: str
    lo_m: float
    hi_m: float
    detector: str
    cutoff_m: float  # lambda_c at operating temperature [m] (Table 4.1)
    cutoff_ambient_m: float  # lambda_c,amb at 300 K [m] (Table 4.1)
    ra_ohm_m2: float  # resistance-area product RA [ohm m^2] (Table 4.1)


MWIR = Band("mwir", 3.4e-6, 4.2e-6, "InSb", 5.5e-6, 7e-6, 1e3)
LWIR = Band("lwir", 8.5e-6, 12e-6, "HgCdTe", 13.75e-6, 7.293e-6, 1.5e-3)
BANDS = {b.name: b for b in (MWIR, LWIR)}


@dataclass(frozen=True)
class Scenario:
    """Table 4.1 inputs (SI).  Thesis symbols in the comments."""

    # engagement (section 4.1)
    ground_range_m: float = 7.5e3
    target_altitude_m: float = 13.9e3
    observer_altitude_m: float = 0.0
    target_distance_m: float = 15794.0  # s_trg
    # target
    peak_temperature_k: float = 800.0  # hot-spot peak (section 3.2.2)
    body_temperature_k: float = 300.0
    hotspot_sigma_m: float = 0.2
    target_radius_m: float = 0.5  # r_trg
    target_sample_m: float = 5e-3  # Delta x_trg
    target_samples: int = 1024  # N
    rho_spec: float = 0.2  # specular reflectivity (study range 0..1)
    rho_diff: float = 0.3  # diffuse reflectivity (study range 0..1)
    # optics
    aperture_m: float = 0.6  # D_opt
    obscuration_m: float = 0.2  # D_obsc
    focal_length_m: float = 6.0  # f
    filter_transmission: float = 0.95  # tau_filter in band, 0 outside
    # detector
    operating_temperature_k: float = 77.0  # T_opr
    ambient_temperature_k: float = 300.0  # T_amb
    dark_current_fom_a_m2: float = 5e-7  # D_FM
    pixel_pitch_m: float = 25e-6  # w_det
    detector_thickness_m: float = 10e-6  # l_x
    integration_times_s: tuple = (0.125e-3, 1e-3)  # tau
    fpa_pixels: int = 256  # N_det
    cte: float = 0.99999
    c_input_f: float = 1e-14  # C_I
    c_output_f: float = 1e-13  # C_S
    transconductance_s: float = 5e-4  # g_m
    bands: dict = field(default_factory=lambda: dict(BANDS))

    @property
    def slant_range_m(self) -> float:
        """Observer-to-target distance from the geometry [m]."""
        return math.hypot(self.ground_range_m, self.target_altitude_m - self.observer_altitude_m)

    @property
    def elevation_deg(self) -> float:
        """Observation elevation angle above the horizon [deg] (61.6 in the thesis)."""
        return math.degrees(math.atan2(self.target_altitude_m - self.observer_altitude_m, self.ground_range_m))

    @property
    def f_number(self) -> float:
        return self.focal_length_m / self.aperture_m

    @property
    def effective_aperture_m2(self) -> float:
        """A_eff = pi/4 (D^2 - D_obsc^2) [m^2] (eq. 3.14)."""
        return math.pi / 4 * (self.aperture_m**2 - self.obscuration_m**2)

    @property
    def ifov_rad(self) -> float:
        """Instantaneous field of view of one pixel, w_det / f [rad]."""
        return self.pixel_pitch_m / self.focal_length_m

    @property
    def pixel_footprint_m(self) -> float:
        """Pixel footprint at the target, IFOV x range [m]."""
        return self.ifov_rad * self.target_distance_m


DEFAULT = Scenario()
