"""The thesis' closed-form radiometry (eqs. 3.1-3.2, 3.14-3.25) and the exact forms the renders must match.

Units: wavelength in m, radiance in W/(m^2 sr m), irradiance in W/(m^2 m),
angles in degrees where named ``_deg``, temperatures in K.

Background irradiance of a surface under a zenith-banded sky
------------------------------------------------------------
The thesis (section 3.2.6) divides the sky into five zenith bands with borders
22.5, 67.5, 112.5, 157.5 deg and weights them 0.23, 1.11, 0.46, 1.11, 0.23 sr
(eq. 3.24), from eq. 3.23.  Two things differ from the exact geometry:

1. **Eq. 3.23 erratum**: its printed right-hand side pi (sin^2 t2 - sin^2 t1) is
   twice its own integral int_0^pi int_t1^t2 cos t sin t dt dphi =
   (pi/2)(sin^2 t2 - sin^2 t1); the weights of eq. 3.24 follow the integral,
   not the printed right-hand side (:func:`thesis_band_weights` uses the integral).
2. **Geometry**: eq. 3.23 treats the zenith band borders as cones about the
   surface normal (cos t_d is the cosine to the normal).  For the thesis'
   vertical missile side the normal is horizontal, and a zenith band [z1, z2]
   subtends the projected solid angle [z - sin z cos z]_{z1}^{z2}
   (:func:`vertical_band_weights`): 0.0391, 0.7854, 1.4925, 0.7854, 0.0391 sr,
   concentrating the weight on the horizon band.  Both sum to pi.

:func:`irradiance` integrates any zenith profile exactly for any normal tilt;
the renders are compared with it.  The thesis form is kept, labelled, for
comparison (:func:`thesis_background_irradiance`).
"""
from __future__ import annotations

import math

import numpy as np

from mitsuba_ir.physics.radiometry import planck

THESIS_EDGES_DEG = (22.5, 67.5, 112.5, 157.5)
THESIS_WEIGHTS_PRINTED_SR = (0.23, 1.11, 0.46, 1.11, 0.23)  # eq. 3.24 as printed


# --------------------------------------------------------------------------- band weights
def vertical_band_weights(edges_deg=THESIS_EDGES_DEG) -> np.ndarray:
    """Exact projected solid angles [sr] of the zenith bands [0, e1], ..., [eN, 180] deg seen by a
    surface with a horizontal normal: int int max(0, n.w) dw = [z - sin z cos z]_{z1}^{z2}.

    Parameters
    ----------
    edges_deg : sequence of float
        The zenith-band borders [deg], ascending, inside (0, 180).

    Returns
    -------
    ndarray
        The projected solid angle of each band [sr] (one more than the borders).
    """
    z = np.radians(np.concatenate([[0.0], np.asarray(edges_deg, float), [180.0]]))
    f = z - np.sin(z) * np.cos(z)
    return np.diff(f)


def horizontal_band_weights(edges_deg=THESIS_EDGES_DEG, facing: str = "up") -> np.ndarray:
    """Projected solid angles [sr] of zenith bands for a horizontal surface facing ``up`` (normal
    = zenith) or ``down``: pi (sin^2 z2 - sin^2 z1) over the bands in the hemisphere it faces.

    Parameters
    ----------
    edges_deg : sequence of float
        The zenith-band borders [deg].
    facing : {"up", "down"}
        The hemisphere the surface faces.

    Returns
    -------
    ndarray
        The projected solid angle of each band [sr]; 0 for the bands behind the surface.
    """
    z = np.radians(np.concatenate([[0.0], np.asarray(edges_deg, float), [180.0]]))
    if facing not in ("up", "down"):
        raise ValueError(f"facing must be 'up' or 'down', got {facing!r}")
    c = np.cos(z)
    c = np.clip(c, 0, 1) if facing == "up" else np.clip(-c, 0, 1)
    return np.abs(np.diff(math.pi * (1 - c * c))) * 1.0


def thesis_band_weights(edges_deg=THESIS_EDGES_DEG) -> np.ndarray:
    """Eq. 3.23-3.24 weights [sr]: (pi/2) |sin^2 t2 - sin^2 t1| with the band borders taken as
    angles from the surface normal over half the azimuths, a band that straddles 90 deg split
    there.  For the default edges: 0.2300, 1.1107, 0.4600, 1.1107, 0.2300 (sum pi).

    Parameters
    ----------
    edges_deg : sequence of float
        The zenith-band borders [deg].

    Returns
    -------
    ndarray
        The eq. 3.24 weights [sr], one per band.
    """
    full = [0.0] + list(edges_deg) + [180.0]
    out = []
    for a, b in zip(full, full[1:]):
        parts = [(a, b)] if (b <= 90 or a >= 90) else [(a, 90.0), (90.0, b)]
        out.append(sum(0.5 * math.pi * abs(math.sin(math.radians(q)) ** 2 - math.sin(math.radians(p)) ** 2)
                       for p, q in parts))
    return np.array(out)


# --------------------------------------------------------------------------- exact irradiance
def _azimuth_kernel(z, tilt):
    """K(z) = int_0^2pi max(0, n.w) dphi for a direction at zenith z and a normal tilted by ``tilt``
    from the zenith (radians)."""
    a = math.cos(tilt) * np.cos(z)
    b = math.sin(tilt) * np.sin(z)
    out = np.where(a >= b, 2 * np.pi * a, 0.0)
    mid = (a < b) & (a > -b)
    with np.errstate(invalid="ignore", divide="ignore"):
        phi0 = np.arccos(np.clip(-a / np.where(b > 0, b, 1.0), -1, 1))
    return np.where(mid, 2 * (a * phi0 + b * np.sin(phi0)), out)


def profile_at(zenith_deg, profile_zenith_deg, profiles, interpolate: bool = True, edges_deg=None):
    """Sky radiance at zenith angle(s) [deg] from profiles (n_prof, n_lambda): linear in zenith
    between ``profile_zenith_deg`` (clamped), as the ``banded_sky`` plugin with ``interpolate``;
    or flat bands between ``edges_deg``.  Returns (n_z, n_lambda).

    Parameters
    ----------
    zenith_deg : float or ndarray
        Zenith angle(s) [deg].
    profile_zenith_deg : sequence of float
        The zenith angles [deg] of the tabulated profiles.
    profiles : ndarray, shape (n_prof, n_lambda)
        The sky radiance of each profile [W m-2 sr-1 m-1].
    interpolate : bool
        Linear in zenith between the profiles (True) or flat bands between ``edges_deg`` (False).
    edges_deg : sequence of float, optional
        The bands' borders [deg] (with ``interpolate`` False).

    Returns
    -------
    ndarray, shape (n_z, n_lambda)
        The sky radiance at each zenith angle [W m-2 sr-1 m-1].
    """
    z = np.atleast_1d(np.asarray(zenith_deg, float))
    P = np.asarray(profiles, float)
    if interpolate:
        idx, w = _interpolation_nodes(z, profile_zenith_deg)
        return P[idx] * (1 - w)[:, None] + P[idx + 1] * w[:, None]
    return P[_band_index(z, edges_deg)]


def _interpolation_nodes(z, profile_zenith_deg) -> tuple:
    """(lower profile index, weight of the upper one) of :func:`profile_at`'s linear interpolation at zeniths
    ``z`` [deg] (clamped to the profiles' range)."""
    pz = np.asarray(profile_zenith_deg, float)
    idx = np.clip(np.searchsorted(pz, z, side="left") - 1, 0, len(pz) - 2)
    return idx, np.clip((z - pz[idx]) / (pz[idx + 1] - pz[idx]), 0, 1)


def _band_index(z, edges_deg) -> np.ndarray:
    """The flat band of each zenith ``z`` [deg] between ``edges_deg`` (default the thesis')."""
    e = np.asarray(edges_deg if edges_deg is not None else THESIS_EDGES_DEG, float)
    return np.searchsorted(e, z, side="right")


def profile_weights(weights, zenith_deg, n_profiles: int, profile_zenith_deg, interpolate: bool = True,
                    edges_deg=None) -> np.ndarray:
    """sum_i weights_i profile_at(zenith_i) = profile_weights(...) @ profiles: the weight each profile gets in a
    weighted sum of :func:`profile_at` (linear in the profiles), without forming the (n_z, n_lambda) radiances.

    Parameters
    ----------
    weights : ndarray, shape (n_z,)
        The sum's weights [any unit].
    zenith_deg : ndarray, shape (n_z,)
        The zeniths [deg].
    n_profiles : int
        The number of profiles [1].
    profile_zenith_deg : sequence of float
        As in :func:`profile_at` [deg].
    interpolate : bool
        As in :func:`profile_at`.
    edges_deg : sequence of float, optional
        As in :func:`profile_at` [deg].

    Returns
    -------
    ndarray, shape (n_profiles,)
        [the weights' unit].
    """
    z = np.atleast_1d(np.asarray(zenith_deg, float))
    wt = np.broadcast_to(np.asarray(weights, float), z.shape)
    if not interpolate:
        return np.bincount(_band_index(z, edges_deg), wt, minlength=n_profiles)
    idx, w = _interpolation_nodes(z, profile_zenith_deg)
    return np.bincount(idx, wt * (1 - w), minlength=n_profiles) + np.bincount(idx + 1, wt * w, minlength=n_profiles)


def irradiance(profile_zenith_deg, profiles, normal_zenith_deg: float = 90.0, interpolate: bool = True,
               edges_deg=None, nodes: int = 96) -> np.ndarray:
    """Exact irradiance [W/(m^2 m)] on a surface whose normal is ``normal_zenith_deg`` from the
    zenith, under the azimuthally symmetric sky of :func:`profile_at` (radiance per m).

    Gauss-Legendre quadrature on each piece between the profile angles / band edges and the
    kinks of the azimuth kernel (where the surface's horizon crosses the zenith circle), so
    steps and kinks sit on piece boundaries (relative error < 1e-9).

    Parameters
    ----------
    profile_zenith_deg : sequence of float
        The zenith angles [deg] of the tabulated profiles.
    profiles : ndarray, shape (n_prof, n_lambda)
        The sky radiance of each profile [W m-2 sr-1 m-1].
    normal_zenith_deg : float
        The surface normal's angle from the zenith [deg].
    interpolate : bool
        As in :func:`profile_at`.
    edges_deg : sequence of float, optional
        As in :func:`profile_at` [deg].
    nodes : int
        Gauss-Legendre nodes per piece [1].

    Returns
    -------
    ndarray, shape (n_lambda,)
        The irradiance on the surface [W m-2 m-1].
    """
    tilt = math.radians(normal_zenith_deg)
    brk = {0.0, math.pi}
    brk.update(math.radians(float(z)) for z in (profile_zenith_deg if interpolate else
                                                  (edges_deg if edges_deg is not None else THESIS_EDGES_DEG)))
    for k in (math.pi / 2 - tilt, math.pi / 2 + tilt, tilt - math.pi / 2, 3 * math.pi / 2 - tilt):
        if 0 < k < math.pi:
            brk.add(k)
    brk = sorted(brk)
    x, w = np.polynomial.legendre.leggauss(nodes)
    zs, ws = [], []
    for a, b in zip(brk, brk[1:]):
        if b - a > 1e-15:
            zs.append(0.5 * (b - a) * x + 0.5 * (a + b))
            ws.append(0.5 * (b - a) * w)
    z, wq = np.concatenate(zs), np.concatenate(ws)
    K = _azimuth_kernel(z, tilt) * np.sin(z)
    P = np.asarray(profiles, float)
    c = profile_weights(wq * K, np.degrees(z), P.shape[0], profile_zenith_deg, interpolate, edges_deg)
    return np.tensordot(c, P, axes=1)


def thesis_background_irradiance(band_radiances) -> np.ndarray:
    """Eq. 3.24 as printed: E = 0.23 L1 + 1.11 L2 + 0.46 L3 + 1.11 L4 + 0.23 L5 (radiance per m
    -> irradiance per m).  ``band_radiances``: (5, n_lambda), profiles at 0, 45, 90, 135, 180 deg.

    Parameters
    ----------
    band_radiances : ndarray, shape (5, n_lambda)
        The sky radiance at 0, 45, 90, 135, 180 deg [W m-2 sr-1 m-1].

    Returns
    -------
    ndarray, shape (n_lambda,)
        The eq. 3.24 irradiance [W m-2 m-1].
    """
    w = np.asarray(THESIS_WEIGHTS_PRINTED_SR)
    return np.tensordot(w, np.asarray(band_radiances, float), axes=1)


# --------------------------------------------------------------------------- surface radiance
def lambertian_surface_radiance(lam_m, temperature_k, rho_spec, rho_diff, e_bkg, l_spec):
    """Radiance [W/(m^2 sr m)] leaving a Lambertian, fractional-specular surface (b = 0):
    eps B(T) + rho_d E_bkg/pi + rho_s L_spec with eps = 1 - rho_s - rho_d (eqs. 3.8, 3.17, 3.20, 3.21).

    Parameters
    ----------
    lam_m : float or ndarray
        Wavelength [m].
    temperature_k : float or ndarray
        Surface temperature [K].
    rho_spec, rho_diff : float
        Specular and diffuse reflectivity [1]; eps = 1 - rho_spec - rho_diff.
    e_bkg : float or ndarray
        Background irradiance on the surface [W m-2 m-1].
    l_spec : float or ndarray
        Radiance from the mirror direction [W m-2 sr-1 m-1].

    Returns
    -------
    ndarray
        The leaving radiance [W m-2 sr-1 m-1].
    """
    eps = 1.0 - rho_spec - rho_diff
    return eps * planck(lam_m, temperature_k) + rho_diff * np.asarray(e_bkg) / math.pi + rho_spec * np.asarray(l_spec)


def at_aperture_radiance(lam_m, tau_atm, l_surface, l_path):
    """tau_atm L_surface + L_path [W/(m^2 sr m)]: what the aperture sees of a target pixel.

    Parameters
    ----------
    lam_m : float or ndarray
        Wavelength [m] (for the broadcast shape only).
    tau_atm : float or ndarray
        Path transmittance [1].
    l_surface : float or ndarray
        Radiance leaving the target [W m-2 sr-1 m-1].
    l_path : float or ndarray
        Path radiance [W m-2 sr-1 m-1].

    Returns
    -------
    ndarray
        The at-aperture radiance [W m-2 sr-1 m-1].
    """
    return np.asarray(tau_atm) * np.asarray(l_surface) + np.asarray(l_path)


# --------------------------------------------------------------------------- optics (eqs. 3.1-3.2, 3.14-3.25)
def image_distance(focal_length_m: float, object_distance_m: float) -> float:
    """Gaussian lens equation (eq. 3.1): s_img = f s_trg / (s_trg - f) [m].

    Parameters
    ----------
    focal_length_m : float
        Focal length f [m].
    object_distance_m : float
        Object distance s_trg [m], > f.

    Returns
    -------
    float
        The image distance s_img [m].
    """
    if object_distance_m <= focal_length_m:
        raise ValueError("object distance must exceed the focal length")
    return focal_length_m * object_distance_m / (object_distance_m - focal_length_m)


def magnification(focal_length_m: float, object_distance_m: float) -> float:
    """M_opt = s_img / s_trg (eq. 3.2, dimensionless).

    Parameters
    ----------
    focal_length_m : float
        Focal length [m].
    object_distance_m : float
        Object distance [m].

    Returns
    -------
    float
        The optical magnification M_opt [1].
    """
    return image_distance(focal_length_m, object_distance_m) / object_distance_m


def effective_aperture(d_opt_m: float, d_obsc_m: float) -> float:
    """A_eff = pi/4 (D_opt^2 - D_obsc^2) [m^2] (eq. 3.14).

    Parameters
    ----------
    d_opt_m : float
        Aperture diameter [m].
    d_obsc_m : float
        Central obscuration's diameter [m].

    Returns
    -------
    float
        The unobscured collecting area [m^2].
    """
    if d_obsc_m < 0 or d_obsc_m >= d_opt_m:
        raise ValueError("need 0 <= D_obsc < D_opt")
    return math.pi / 4 * (d_opt_m**2 - d_obsc_m**2)


def image_irradiance(radiance, a_eff_m2: float, s_img_m: float, tau_opt=1.0, tau_filter=1.0):
    """E = tau_opt tau_filter (A_eff / s_img^2) L (eqs. 3.15-3.22): radiance per m -> W/(m^2 m).

    Parameters
    ----------
    radiance : float or ndarray
        At-aperture radiance [W m-2 sr-1 m-1].
    a_eff_m2 : float
        Effective aperture area [m^2].
    s_img_m : float
        Image distance [m].
    tau_opt, tau_filter : float or ndarray
        Optics and filter transmittance [1].

    Returns
    -------
    ndarray
        The focal-plane irradiance [W m-2 m-1].
    """
    return np.asarray(tau_opt) * np.asarray(tau_filter) * (a_eff_m2 / s_img_m**2) * np.asarray(radiance)


def thesis_total_irradiance(lam_m, temperature_k, rho_spec, rho_diff, tau_atm, l_path, l_spec, e_bkg,
                            a_eff_m2, s_img_m, tau_opt=1.0, tau_filter=1.0):
    # size: one parameter per symbol of the thesis' equation
    """Eq. 3.25 = 3.17 + 3.19 + 3.20 + 3.22 [W/(m^2 m)] for one target pixel.

    Parameters
    ----------
    lam_m : float or ndarray
        Wavelength [m].
    temperature_k : float or ndarray
        Target temperature [K].
    rho_spec, rho_diff : float
        Specular and diffuse reflectivity [1].
    tau_atm : float or ndarray
        Path transmittance [1].
    l_path : float or ndarray
        Path radiance [W m-2 sr-1 m-1].
    l_spec : float or ndarray
        Radiance from the mirror direction [W m-2 sr-1 m-1].
    e_bkg : float or ndarray
        Background irradiance [W m-2 m-1].
    a_eff_m2 : float
        Effective aperture area [m^2].
    s_img_m : float
        Image distance [m].
    tau_opt, tau_filter : float or ndarray
        Optics and filter transmittance [1].

    Returns
    -------
    ndarray
        The focal-plane irradiance of the pixel [W m-2 m-1].
    """
    l_surf = lambertian_surface_radiance(lam_m, temperature_k, rho_spec, rho_diff, e_bkg, l_spec)
    return image_irradiance(at_aperture_radiance(lam_m, tau_atm, l_surf, l_path), a_eff_m2, s_img_m,
                            tau_opt, tau_filter)


def specular_zenith_deg(view_elevation_deg: float, normal_zenith_deg: float = 90.0) -> float:
    """Zenith angle [deg] of the mirror direction for an observer seen from the target at
    ``view_elevation_deg`` below the horizon, for a surface normal in the observer's vertical
    plane, tilted ``normal_zenith_deg`` from the zenith.

    Parameters
    ----------
    view_elevation_deg : float
        The observer's elevation seen from the target [deg].
    normal_zenith_deg : float
        The surface normal's angle from the zenith [deg].

    Returns
    -------
    float
        The mirror direction's zenith angle [deg].
    """
    el = math.radians(view_elevation_deg)
    v = np.array([-math.cos(el), -math.sin(el)])  # towards the observer (horizontal, vertical)
    t = math.radians(normal_zenith_deg)
    n = np.array([-math.sin(t), math.cos(t)])
    r = 2 * np.dot(n, v) * n - v
    return math.degrees(math.acos(np.clip(r[1], -1, 1)))
