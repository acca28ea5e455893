"""The figure of ``mitsuba-ir atmosphere``: transmittance, path radiances and the radiance arriving at the target."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mitsuba_ir.config.scenario import BANDS
from mitsuba_ir.io.track import band_mean
from mitsuba_ir.report.figures import save_png, subplots


def figure(atm, path: Path, title: str = "") -> Path:
    """Four panels against wavelength [um]: observer -> target transmittance; path radiance to the target and to
    space (dashed: their solar-scattering parts); the radiance arriving at the target from each zenith angle
    [W/(m^2 sr um)]; the direct solar irradiance at the target [W/(m^2 um)] (empty without a sun).

    Parameters
    ----------
    atm : Atmosphere
        The atmosphere.
    path : Path
        The PNG.
    title : str
        Its title.

    Returns
    -------
    Path
    """
    lam_um = np.asarray(atm.wavelength_m) * 1e6
    fig, ax = subplots(1, 4, figsize=(19, 4.2))
    ax[0].plot(lam_um, atm.tau, "k-")
    ax[0].set_ylabel("transmittance")
    ax[0].set_title("observer -> target")
    ax[1].semilogy(lam_um, np.maximum(atm.path_target * 1e-6, 1e-12), label="observer -> target")
    ax[1].semilogy(lam_um, np.maximum(atm.path_space * 1e-6, 1e-12), label="observer -> space")
    if atm.solar_path_target is not None:
        ax[1].semilogy(lam_um, np.maximum(atm.solar_path_target * 1e-6, 1e-12), "C0--", label="solar part, target")
        ax[1].semilogy(lam_um, np.maximum(atm.solar_path_space * 1e-6, 1e-12), "C1--", label="solar part, space")
    ax[1].set_ylabel("path radiance [W/(m^2 sr um)]")
    ax[1].legend(fontsize=8)
    for z, prof in zip(atm.incident_zenith_deg, atm.incident):
        ax[2].semilogy(lam_um, np.maximum(prof * 1e-6, 1e-12), label=f"from zenith {z:g} deg")
    ax[2].set_ylabel("radiance arriving at the target [W/(m^2 sr um)]")
    ax[2].legend(fontsize=7)
    e = atm.solar_irradiance_at(atm.wavelength_m) * 1e-6
    ax[3].plot(lam_um, e, "C3-")
    sun = atm.sun
    ax[3].set_title("direct sun at the target" + (f" (zenith {sun.zenith_deg:.1f} deg)" if sun is not None
                                                   else ": no sun modelled"), fontsize=9)
    ax[3].set_ylabel("solar irradiance [W/(m^2 um)]")
    for a in ax:
        a.set_xlabel("wavelength [um]")
        a.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save_png(fig, Path(path))


def track_figure(geometry, atmospheres: list, path: Path, title: str = "") -> Path:
    """Three panels against time [s]: the engagement's range [km] (and its elevation and aspect [deg] on a second
    axis); the band-mean observer -> target transmittance per band; the band-mean target path radiance per band
    [W/(m^2 sr um)].

    Parameters
    ----------
    geometry : EngagementGeometry
        The frames' geometry.
    atmospheres : list of Atmosphere
        One per frame.
    path : Path
        The PNG.
    title : str
        Its title.

    Returns
    -------
    Path
    """

    t = np.asarray(geometry.time_s)
    fig, ax = subplots(1, 3, figsize=(16, 4.2))
    ax[0].plot(t, np.asarray(geometry.range_m) / 1e3, "k-", label="range")
    ax[0].set_ylabel("range [km]")
    twin = ax[0].twinx()
    twin.plot(t, geometry.elevation_deg, "C0--", label="elevation")
    twin.plot(t, geometry.aspect_deg, "C1:", label="aspect")
    twin.set_ylabel("angle [deg]")
    twin.legend(fontsize=8, loc="best")
    ax[0].set_title("geometry: range (solid, left axis)")
    fig.subplots_adjust(wspace=0.45)
    for b in BANDS.values():
        ax[1].plot(t, [band_mean(a, "tau", b) for a in atmospheres],
                   label=f"{b.name.upper()} {b.lo_m * 1e6:g}-{b.hi_m * 1e6:g} um")
        ax[2].plot(t, [band_mean(a, "path_target", b) * 1e-6 for a in atmospheres],
                   label=b.name.upper())
    ax[1].set_ylabel("band-mean transmittance")
    ax[1].legend(fontsize=8)
    ax[1].set_title("observer -> target")
    ax[2].set_ylabel("band-mean path radiance [W/(m^2 sr um)]")
    ax[2].legend(fontsize=8)
    for a in ax:
        a.set_xlabel("time [s]")
    if title:
        fig.suptitle(title, fontsize=9)
    return save_png(fig, path)
