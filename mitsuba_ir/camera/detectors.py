"""Detector materials: bandgap, absorption, spectral quantum efficiency (thesis eqs. 2.35-2.36, 3.36-3.37).

Units: wavelength in m, temperature in K, energies in eV inside the material
models (converted with scipy.constants), absorption coefficient in m^-1,
thickness in m.  Every material parameter lives in :data:`MATERIALS` with its
citation.

Quantum efficiency of a bare slab (no AR coating), thesis eq. 2.35 in its
consistent form::

    eta(lambda) = (1 - R) (1 - exp(-alpha(lambda) l_x)),   R = ((n - 1)/(n + 1))^2

**Erratum**: the printed eq. 2.35 has exp(+alpha l_x), which exceeds 1 for any
absorbing material; the derivation (Beer-Lambert absorption in a slab of
thickness l_x) requires exp(-alpha l_x).

HgCdTe composition: the thesis' 13.78 um cutoff material is Hg(0.8)Cd(0.2)Te,
i.e. Cd fraction x = 0.20 (its text's "Hg0.2Cd0.8Te" would cut off near
1.1 um).  With the Hansen-Schmit-Casselman bandgap, x = 0.200 at 77 K gives
a 14.9 um cutoff; the thesis' measured 13.78 um (Polk's data) corresponds to
x = 0.2043 in that formula.  The default material is solved for the thesis'
cutoff (:func:`hgcdte_x_for_cutoff`); ``x`` can be given instead.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import constants as C

EV = C.electron_volt  # J per eV
HC_EV_M = C.h * C.c / EV  # eV m  (1.23984e-6)
K_EV = C.k / EV  # eV / K

#: Material data, each with its source.
MATERIALS = {
    "insb": {
        # Varshni parameters of InSb: Vurgaftman, Meyer & Ram-Mohan, J. Appl. Phys. 89, 5815 (2001), Table III:
        # Eg(0) = 0.235 eV, alpha = 0.32 meV/K, beta = 170 K  ->  Eg(77 K) = 0.2273 eV (cutoff 5.45 um)
        "Eg0_eV": 0.235, "varshni_alpha_eV_K": 0.32e-3, "varshni_beta_K": 170.0,
        # absorption above/below the gap, thesis eqs. 3.36-3.37 after Dereniak & Boreman (1996) p. 90:
        # a0 = 1.9e4 cm^-1 eV^-1/2, a0' = 800 cm^-1
        "a0_per_m": 1.9e4 * 100.0, "a0p_per_m": 800.0 * 100.0,
        # real refractive index near 4 um, ~3.95 (Palik, Handbook of Optical Constants, 1985, p. 495; thesis 3.4.2)
        "n": 3.95,
        "ra_ohm_m2": 1e3,  # RA at 77 K, Table 4.1 (1e7 ohm cm^2, Dereniak p. 308)
    },
    "hgcdte": {
        # Hansen, Schmit & Casselman, J. Appl. Phys. 53, 7099 (1982):
        # Eg = -0.302 + 1.93 x - 0.81 x^2 + 0.832 x^3 + 5.35e-4 T (1 - 2x)  [eV]
        "hsc": (-0.302, 1.93, -0.81, 0.832, 5.35e-4),
        # Kane-region absorption alpha = alpha_g exp(sqrt(beta (E - Eg))) with
        # alpha_g = -65 + 1.88 T + (8694 - 10.31 T) x [cm^-1], beta = -1 + 0.083 T + (21 - 0.13 T) x [eV^-1]:
        # Chu, Li, Liu & Tang, J. Appl. Phys. 75, 1234 (1994)
        "kane_alpha_g": (-65.0, 1.88, 8694.0, -10.31), "kane_beta": (-1.0, 0.083, 21.0, -0.13),
        # Urbach tail below the gap: alpha = alpha_0 exp(delta (E - E0) / (k T)),
        # ln alpha_0 = -18.5 + 45.68 x [cm^-1], E0 = -0.355 + 1.77 x [eV], delta fixed by continuity with
        # alpha_g at Eg: Chu, Mi & Tang, J. Appl. Phys. 71, 3955 (1992)
        "urbach_ln_alpha0": (-18.5, 45.68), "urbach_E0": (-0.355, 1.77),
        # real refractive index of x ~ 0.2 in the LWIR, ~3.5 (Liu, Chu & Tang, J. Appl. Phys. 75, 4176 (1994))
        "n": 3.5,
        "ra_ohm_m2": 1.5e-3,  # RA at 77 K, Table 4.1 (15 ohm cm^2, thesis figure 3.15 after Dereniak p. 323)
        "thesis_cutoff_m": 13.78e-6,  # at 77 K (thesis 3.4.2, Polk)
    },
}


def insb_bandgap_ev(temperature_k):
    """InSb bandgap [eV] at T [K] (Varshni, Vurgaftman et al. 2001)."""
    p = MATERIALS["insb"]
    t = np.asarray(temperature_k, float)
    return p["Eg0_eV"] - p["varshni_alpha_eV_K"] * t**2 / (t + p["varshni_beta_K"])


def hgcdte_bandgap_ev(x, temperature_k):
    """Hg(1-x)Cd(x)Te bandgap [eV] (Hansen-Schmit-Casselman 1982); x = Cd fraction."""
    a, b, c, d, e = MATERIALS["hgcdte"]["hsc"]
    t = np.asarray(temperature_k, float)
    return a + b * x + c * x**2 + d * x**3 + e * t * (1 - 2 * x)


def hgcdte_x_for_cutoff(cutoff_m: float, temperature_k: float) -> float:
    """Cd fraction x whose HSC bandgap at T gives cutoff hc/Eg = ``cutoff_m`` [m]."""
    from scipy.optimize import brentq

    eg = HC_EV_M / cutoff_m
    return float(brentq(lambda x: hgcdte_bandgap_ev(x, temperature_k) - eg, 0.15, 0.6, xtol=1e-12))


@dataclass(frozen=True)
class Detector:
    """A photovoltaic detector material at an operating temperature.

    name: ``insb`` or ``hgcdte``; temperature_k: operating temperature [K];
    thickness_m: absorbing layer l_x [m]; x: Cd fraction (HgCdTe only)."""

    name: str
    temperature_k: float = 77.0
    thickness_m: float = 10e-6
    x: float | None = None

    def __post_init__(self):
        if self.name not in MATERIALS:
            raise ValueError(f"detector must be one of {sorted(MATERIALS)}, got {self.name!r}")
        if not self.temperature_k > 0:
            raise ValueError(f"detector temperature must be > 0 K, got {self.temperature_k}")
        if not self.thickness_m > 0:
            raise ValueError(f"detector thickness must be > 0 m, got {self.thickness_m}")

    @property
    def cd_fraction(self) -> float:
        if self.name != "hgcdte":
            raise ValueError("cd_fraction applies to HgCdTe only")
        if self.x is not None:
            return float(self.x)
        return hgcdte_x_for_cutoff(MATERIALS["hgcdte"]["thesis_cutoff_m"], 77.0)

    def bandgap_ev(self, temperature_k=None):
        """Bandgap [eV] at T [K] (default: the operating temperature)."""
        t = self.temperature_k if temperature_k is None else temperature_k
        return insb_bandgap_ev(t) if self.name == "insb" else hgcdte_bandgap_ev(self.cd_fraction, t)

    def cutoff_m(self, temperature_k=None) -> float:
        """Cutoff wavelength hc/Eg [m]."""
        return float(HC_EV_M / self.bandgap_ev(temperature_k))

    @property
    def refractive_index(self) -> float:
        return MATERIALS[self.name]["n"]

    @property
    def ra_ohm_m2(self) -> float:
        return MATERIALS[self.name]["ra_ohm_m2"]

    def absorption_per_m(self, lam_m):
        """Absorption coefficient alpha(lambda) [m^-1]."""
        lam = np.asarray(lam_m, float)
        E = HC_EV_M / lam
        T = self.temperature_k
        eg = float(self.bandgap_ev())
        if self.name == "insb":
            p = MATERIALS["insb"]
            above = p["a0_per_m"] * np.sqrt(np.clip(E - eg, 0, None)) + p["a0p_per_m"]
            below = p["a0p_per_m"] * np.exp(np.clip((E - eg) / (K_EV * T), -700, 0))
            return np.where(E > eg, above, below)
        p = MATERIALS["hgcdte"]
        x = self.cd_fraction
        a0, a1, a2, a3 = p["kane_alpha_g"]
        alpha_g = (a0 + a1 * T + (a2 + a3 * T) * x) * 100.0  # m^-1
        b0, b1, b2, b3 = p["kane_beta"]
        beta = b0 + b1 * T + (b2 + b3 * T) * x
        ln_a0 = (p["urbach_ln_alpha0"][0] + p["urbach_ln_alpha0"][1] * x) + math.log(100.0)
        e0 = p["urbach_E0"][0] + p["urbach_E0"][1] * x
        slope = (math.log(alpha_g) - ln_a0) / (eg - e0)  # delta/(kT) [1/eV], continuity at Eg
        above = alpha_g * np.exp(np.sqrt(np.clip(beta * (E - eg), 0, None)))
        below = np.exp(ln_a0 + slope * (E - e0))
        return np.where(E > eg, above, below)

    def quantum_efficiency(self, lam_m):
        """eta(lambda) of the bare slab (consistent eq. 2.35), dimensionless in [0, 1)."""
        n = self.refractive_index
        R = ((n - 1) / (n + 1)) ** 2
        return (1 - R) * (1 - np.exp(-self.absorption_per_m(lam_m) * self.thickness_m))


def detector(name: str, temperature_k: float = 77.0, thickness_m: float = 10e-6, x: float | None = None) -> Detector:
    """Detector by name (``insb``/``hgcdte``, case-insensitive; ``mct`` = ``hgcdte``)."""
    key = {"mct": "hgcdte"}.get(name.lower(), name.lower())
    return Detector(key, temperature_k, thickness_m, x)
