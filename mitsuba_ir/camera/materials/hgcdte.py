"""Mercury cadmium telluride Hg(1-x)Cd(x)Te, the LWIR focal-plane array of the thesis (Table 4.1): the
Hansen-Schmit-Casselman bandgap, Kane-region absorption above the gap and an Urbach tail below.

Composition: the thesis' 13.78 um cutoff material is Hg(0.8)Cd(0.2)Te, i.e. Cd fraction x = 0.20 (its text's
"Hg0.2Cd0.8Te" would cut off near 1.1 um).  With the HSC bandgap, x = 0.200 at 77 K gives a 14.9 um cutoff; the
thesis' measured 13.78 um (Polk's data) corresponds to x = 0.2043 in that formula.  The default material is solved
for the thesis' cutoff (:func:`x_for_cutoff`); a detector's ``x`` can be given instead.  Units: eV, K, m, m^-1.
"""
from __future__ import annotations

import math

import numpy as np

from mitsuba_ir.camera.constants import HC_EV_M

#: Material data, each with its source.
DATA = {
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
}


def hsc_bandgap_ev(x, temperature_k):
    """Hg(1-x)Cd(x)Te bandgap [eV] (Hansen-Schmit-Casselman 1982); x = Cd fraction.

    Parameters
    ----------
    x : float or ndarray
        Cd fraction [1].
    temperature_k : float or ndarray
        Temperature [K].

    Returns
    -------
    float or ndarray
        Bandgap [eV].
    """
    a, b, c, d, e = DATA["hsc"]
    t = np.asarray(temperature_k, float)
    return a + b * x + c * x**2 + d * x**3 + e * t * (1 - 2 * x)


def x_for_cutoff(cutoff_m: float, temperature_k: float) -> float:
    """Cd fraction x whose HSC bandgap at T gives cutoff hc/Eg = ``cutoff_m`` [m].

    Parameters
    ----------
    cutoff_m : float
        The cutoff wavelength [m].
    temperature_k : float
        Temperature [K].

    Returns
    -------
    float
        The Cd fraction [1].
    """
    eg = HC_EV_M / cutoff_m
    from scipy.optimize import brentq  # lazy: scipy.optimize costs ~0.1 s to import; every camera start paid it

    return float(brentq(lambda x: hsc_bandgap_ev(x, temperature_k) - eg, 0.15, 0.6, xtol=1e-12))


def cd_fraction(detector) -> float:
    """The detector's Cd fraction: its ``x``, else the thesis' 13.78 um cutoff at 77 K.

    Parameters
    ----------
    detector : Detector
        The detector.

    Returns
    -------
    float
        Its Cd fraction [1].
    """
    if detector.x is not None:
        return float(detector.x)
    return x_for_cutoff(DATA["thesis_cutoff_m"], 77.0)


def bandgap_ev(detector, temperature_k):
    """The detector's bandgap [eV] at T [K].

    Parameters
    ----------
    detector : Detector
        The detector.
    temperature_k : float
        Temperature [K].

    Returns
    -------
    float
        Bandgap [eV].
    """
    return hsc_bandgap_ev(cd_fraction(detector), temperature_k)


def absorption_per_m(detector, lam_m):
    """alpha(lambda) [m^-1]: Kane region above the gap, the Urbach tail below (continuous at Eg).

    Parameters
    ----------
    detector : Detector
        The detector.
    lam_m : float or ndarray
        Wavelength(s) [m].

    Returns
    -------
    ndarray
        alpha [m-1].
    """
    lam = np.asarray(lam_m, float)
    E = HC_EV_M / lam
    T = detector.temperature_k
    eg = float(detector.bandgap_ev())
    p = DATA
    x = cd_fraction(detector)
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
