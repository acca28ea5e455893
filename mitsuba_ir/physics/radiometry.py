"""Blackbody radiometry in SI units (thesis section 2.1).

Every function broadcasts over NumPy arrays and works in float64.

Units (SI throughout; no nm, um or cm at this boundary):

* wavelength ``wavelength_m`` in metres, wavenumber ``wavenumber_m`` in m^-1;
* temperature ``temperature_k`` in kelvin;
* spectral radiance per unit wavelength in W/(m^2 sr m) (energy) or
  photons/(s m^2 sr m) (``photon=True``);
* spectral radiance per unit wavenumber in W/(m^2 sr m^-1);
* band (in-band) radiance in W/(m^2 sr) or photons/(s m^2 sr).

Constants are CODATA values from :mod:`scipy.constants`.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import constants as _c
from scipy import special as _sp

__all__ = [
    "H", "C", "K_B", "SIGMA", "WIEN_B",
    "planck", "band_radiance", "total_radiance",
    "wavenumber_to_wavelength_radiance", "wavelength_to_wavenumber_radiance",
    "tabulated_wavenumber_to_wavelength", "tabulated_wavelength_to_wavenumber",
    "brightness_temperature", "true_temperature_from_brightness",
    "apparent_temperature", "true_temperature_from_apparent",
    "color_temperature", "radiation_temperature", "true_temperature_from_radiation",
    "wien_peak_wavelength",
]

H = _c.h  #: Planck constant [J s]
C = _c.c  #: speed of light in vacuum [m/s]
K_B = _c.k  #: Boltzmann constant [J/K]
SIGMA = _c.Stefan_Boltzmann  #: Stefan-Boltzmann constant [W/(m^2 K^4)]
WIEN_B = _c.Wien  #: Wien wavelength displacement constant [m K]

_C1L = 2.0 * H * C**2  # first radiation constant for radiance [W m^2 / sr]
_C1Q = 2.0 * C  # photon form [m/s / sr]
_C2 = H * C / K_B  # second radiation constant [m K]

# exp(x) overflows float64 beyond ~709.78; the radiance is then < 1e-300 of its
# peak and is returned as exactly 0.
_X_MAX = 700.0


def _x(wavelength_m, temperature_k):
    """x = h c / (lambda k T) with T <= 0 mapped to +inf, without warnings."""
    lam = np.asarray(wavelength_m, dtype=np.float64)
    t = np.asarray(temperature_k, dtype=np.float64)
    lam, t = np.broadcast_arrays(lam, t)
    denom = lam * t
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        x = np.where(denom > 0, _C2 / np.where(denom > 0, denom, 1.0), np.inf)
    return lam, t, x


def planck(wavelength_m, temperature_k, photon: bool = False):
    """Blackbody spectral radiance, eqs. 2.12 (energy) and 2.13 (photon).

    Parameters
    ----------
    wavelength_m : array_like
        Wavelength [m], > 0.
    temperature_k : array_like
        Temperature [K], >= 0.
    photon : bool
        False: W/(m^2 sr m).  True: photons/(s m^2 sr m).

    Returns
    -------
    ndarray (float64), broadcast shape of the inputs.  Exactly 0 at T = 0 K, at
    lambda = inf and where h c/(lambda k T) is so large that exp() would overflow;
    no warning is produced there.  NaN in either input gives NaN there (propagated);
    an infinite temperature raises ValueError.
    """
    lam, t, x = _x(wavelength_m, temperature_k)
    if np.any(lam <= 0):
        raise ValueError("planck: wavelength_m must be > 0 (metres)")
    if np.any(t < 0):
        raise ValueError("planck: temperature_k must be >= 0 (kelvin)")
    if np.any(np.isposinf(t)):
        raise ValueError("planck: temperature_k must be finite (kelvin)")
    nan = np.isnan(lam) | np.isnan(t)
    ok = (x < _X_MAX) & np.isfinite(lam) & ~nan
    xs = np.where(ok, x, 1.0)
    lam_s = np.where(ok, lam, 1.0)
    if photon:
        pre = _C1Q / lam_s**4
    else:
        pre = _C1L / lam_s**5
    out = np.where(ok, pre / np.expm1(xs), np.where(nan, np.nan, 0.0))
    return out if out.ndim else float(out)


def planck_dT(wavelength_m, temperature_k):
    """Temperature derivative of the blackbody spectral radiance, dB/dT [W/(m^2 sr m K)].

    dB/dT = B(lambda, T) x / (T (1 - e^-x)), x = h c/(lambda k T) (differentiating eq. 2.12); 0 where B is 0
    (T = 0 K, exp overflow); NaN propagates.  ``wavelength_m`` [m], ``temperature_k`` [K]; broadcasts.

    Parameters
    ----------
    wavelength_m : float or ndarray
        Wavelength [m].
    temperature_k : float or ndarray
        Temperature [K].

    Returns
    -------
    float or ndarray
        dB/dT [W m-2 sr-1 m-1 K-1].
    """
    lam, t, x = _x(wavelength_m, temperature_k)
    B = np.asarray(planck(lam, t), float)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(B > 0, B * x / (np.where(t > 0, t, 1.0) * -np.expm1(-np.where(B > 0, x, 1.0))),
                     np.where(np.isnan(B), np.nan, 0.0))
    return d if d.ndim else float(d)


# ----------------------------------------------------------------------------
# In-band radiance: integral of x^n/(e^x - 1) from x to infinity, n = 3 (energy)
# or n = 2 (photon), evaluated by two convergent series.
#  * x >= 2: Widger & Woodall (1976), Bull. Am. Meteorol. Soc. 57, 1217:
#        int_x^inf t^n/(e^t-1) dt = sum_k e^{-kx} sum_j n!/(n-j)! x^(n-j)/k^(j+1)
#  * x < 2:  total minus int_0^x, the latter from the Bernoulli expansion
#        t/(e^t-1) = sum_k B_k t^k/k!  (radius 2 pi)  ->
#        int_0^x t^n/(e^t-1) dt = sum_k B_k x^(k+n)/(k! (k+n)).
# Both reach float64 round-off; tests compare with adaptive quadrature.
# ----------------------------------------------------------------------------
_N_BERN = 60
_BERN = _sp.bernoulli(_N_BERN)  # B_0..B_60 with B_1 = -1/2
_FACT = np.array([math.factorial(k) for k in range(_N_BERN + 1)], dtype=np.float64)
_TOTAL = {3: np.pi**4 / 15.0, 2: 2.0 * _sp.zeta(3.0)}


def _low_integral(x, n: int):
    """int_0^x t^n/(e^t - 1) dt for 0 <= x < 2 (Bernoulli series)."""
    x = np.asarray(x, dtype=np.float64)
    low = np.zeros_like(x)
    for k in range(_N_BERN, -1, -1):  # smallest terms first
        if _BERN[k] == 0.0:
            continue
        low = low + _BERN[k] * x ** (k + n) / (_FACT[k] * (k + n))
    return low


def _tail_integral(x, n: int):
    """int_x^inf t^n/(e^t - 1) dt for x >= 2 (inf allowed; Widger-Woodall series)."""
    x = np.asarray(x, dtype=np.float64)
    out = np.zeros_like(x)
    ok = np.isfinite(x) & (x < _X_MAX)
    if np.any(ok):
        xb = x[ok]
        kmax = int(np.ceil(40.0 / xb.min())) + 1
        acc = np.zeros_like(xb)
        for k in range(kmax, 0, -1):  # smallest terms first
            poly = np.zeros_like(xb)
            coef = 1.0
            for j in range(n + 1):
                poly = poly + coef * xb ** (n - j) / k ** (j + 1)
                coef *= n - j
            acc = acc + np.exp(-k * xb) * poly
        out[ok] = acc
    return out


def _band_integral(xa, xb, n: int):
    """int_xa^xb t^n/(e^t - 1) dt for 0 <= xa <= xb <= inf, choosing for each element
    the combination of series that avoids cancellation."""
    xa = np.asarray(xa, dtype=np.float64)
    xb = np.asarray(xb, dtype=np.float64)
    out = np.zeros_like(xa)
    both_small = xb < 2.0
    both_big = xa >= 2.0
    mixed = ~both_small & ~both_big
    if np.any(both_small):
        out[both_small] = _low_integral(xb[both_small], n) - _low_integral(xa[both_small], n)
    if np.any(both_big):
        out[both_big] = _tail_integral(xa[both_big], n) - _tail_integral(xb[both_big], n)
    if np.any(mixed):
        out[mixed] = (_TOTAL[n] - _tail_integral(xb[mixed], n)) - _low_integral(xa[mixed], n)
    return out


#: Relative band width below which :func:`band_radiance` integrates numerically (see its docstring).
NARROW_BAND = 1e-3


def _band_quadrature(t, lo, hi, photon):
    """8-point Gauss-Legendre integral of planck over [lo, hi] (relative error < 1e-15 for
    (hi - lo) / lo < 1e-3: Planck's law varies on the scale of lambda)."""
    x, w = np.polynomial.legendre.leggauss(8)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    lam = mid[..., None] + half[..., None] * x
    return half * np.sum(w * planck(lam, t[..., None], photon), axis=-1)


def band_radiance(temperature_k, lo_m, hi_m, photon: bool = False):
    """In-band blackbody radiance, eq. 2.14: integral of ``planck`` from lo_m to hi_m.

    Parameters
    ----------
    temperature_k : array_like
        Temperature [K], >= 0.
    lo_m, hi_m : array_like
        Band edges [m], 0 <= lo_m < hi_m (hi_m may be ``np.inf``).
    photon : bool
        False: W/(m^2 sr).  True: photons/(s m^2 sr).

    Returns
    -------
    float or ndarray
        The in-band radiance [W m-2 sr-1] (or [photons s-1 m-2 sr-1]).

    Notes
    -----
    Evaluated analytically (Widger-Woodall series, Bernoulli series for small
    x); relative accuracy ~1e-13, far inside the 1e-9 requirement.  Bands narrower
    than ``NARROW_BAND`` x lo_m, where the difference of two series values would lose
    ~1e-16 / width of its digits, use 8-point Gauss-Legendre quadrature of
    :func:`planck` instead.  NaN in any input gives NaN there; an infinite
    temperature raises ValueError.
    """
    t = np.asarray(temperature_k, dtype=np.float64)
    lo = np.asarray(lo_m, dtype=np.float64)
    hi = np.asarray(hi_m, dtype=np.float64)
    if np.any(t < 0):
        raise ValueError("band_radiance: temperature_k must be >= 0 (kelvin)")
    if np.any(np.isposinf(t)):
        raise ValueError("band_radiance: temperature_k must be finite (kelvin)")
    if np.any(lo < 0) or np.any(hi <= lo):
        raise ValueError("band_radiance: need 0 <= lo_m < hi_m (metres)")
    t, lo, hi = np.broadcast_arrays(t, lo, hi)
    nan = np.isnan(t) | np.isnan(lo) | np.isnan(hi)
    if np.any(nan):  # evaluate the rest, NaN where any input is NaN
        out = np.full(t.shape, np.nan)
        good = ~nan
        if np.any(good):
            out[good] = band_radiance(t[good], lo[good], hi[good], photon)
        return out if out.ndim else float(out)
    narrow = np.isfinite(hi) & (hi - lo < NARROW_BAND * np.where(lo > 0, lo, 1.0)) & (lo > 0)
    if np.any(narrow):
        out = np.empty(t.shape)
        out[narrow] = _band_quadrature(t[narrow], lo[narrow], hi[narrow], photon)
        if np.any(~narrow):
            out[~narrow] = band_radiance(t[~narrow], lo[~narrow], hi[~narrow], photon)
        return out if out.ndim else float(out)
    n = 2 if photon else 3
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        tt = np.where(t > 0, t, 1.0)
        x_lo = np.where(lo > 0, _C2 / (np.where(lo > 0, lo, 1.0) * tt), np.inf)  # short wavelength -> large x
        x_hi = np.where(np.isfinite(hi), _C2 / (np.where(np.isfinite(hi), hi, 1.0) * tt), 0.0)
    integral = _band_integral(x_hi.ravel(), x_lo.ravel(), n)
    integral = integral.reshape(t.shape)
    if photon:
        pre = 2.0 * (K_B * tt) ** 3 / (H**3 * C**2)
    else:
        pre = 2.0 * (K_B * tt) ** 4 / (H**3 * C**2)
    out = np.where(t > 0, pre * integral, 0.0)
    return out if out.ndim else float(out)


def total_radiance(temperature_k, photon: bool = False):
    """Radiance over all wavelengths: sigma T^4 / pi [W/(m^2 sr)], or the photon form
    2 zeta(3) * 2 (k T)^3 / (h^3 c^2) [photons/(s m^2 sr)] with ``photon=True``.

    Parameters
    ----------
    temperature_k : float or ndarray
        Temperature [K].
    photon : bool
        Photon radiance instead of power.

    Returns
    -------
    float or ndarray
        [W m-2 sr-1] or [photons s-1 m-2 sr-1].
    """
    t = np.asarray(temperature_k, dtype=np.float64)
    if photon:
        out = 2.0 * (K_B * t) ** 3 / (H**3 * C**2) * _TOTAL[2]
    else:
        out = SIGMA * t**4 / np.pi
    return out if out.ndim else float(out)


# ----------------------------------------------------------------------------
# Wavenumber <-> wavelength (eq. 3.18).  nu = 1/lambda [m^-1];
# L_lambda d(lambda) = L_nu d(nu) -> L_lambda = L_nu nu^2 = L_nu / lambda^2.
# ----------------------------------------------------------------------------
def wavenumber_to_wavelength_radiance(radiance_per_wavenumber, wavenumber_m):
    """Spectral radiance per unit wavenumber [W/(m^2 sr m^-1)] at wavenumber [m^-1]
    -> per unit wavelength [W/(m^2 sr m)] at wavelength 1/wavenumber.

    Parameters
    ----------
    radiance_per_wavenumber : float or ndarray
        [W m-2 sr-1 (m-1)-1].
    wavenumber_m : float or ndarray
        Wavenumber [m-1].

    Returns
    -------
    ndarray
        Radiance per wavelength [W m-2 sr-1 m-1].
    """
    nu = np.asarray(wavenumber_m, dtype=np.float64)
    if np.any(nu <= 0):
        raise ValueError("wavenumber_m must be > 0 (m^-1)")
    return np.asarray(radiance_per_wavenumber, dtype=np.float64) * nu**2


def wavelength_to_wavenumber_radiance(radiance_per_wavelength, wavelength_m):
    """Spectral radiance per unit wavelength [W/(m^2 sr m)] at wavelength [m]
    -> per unit wavenumber [W/(m^2 sr m^-1)] at wavenumber 1/wavelength.

    Parameters
    ----------
    radiance_per_wavelength : float or ndarray
        [W m-2 sr-1 m-1].
    wavelength_m : float or ndarray
        Wavelength [m].

    Returns
    -------
    ndarray
        Radiance per wavenumber [W m-2 sr-1 (m-1)-1].
    """
    lam = np.asarray(wavelength_m, dtype=np.float64)
    if np.any(lam <= 0):
        raise ValueError("wavelength_m must be > 0 (m)")
    return np.asarray(radiance_per_wavelength, dtype=np.float64) * lam**2


def tabulated_wavenumber_to_wavelength(wavenumber_m, radiance_per_wavenumber):
    """Convert a tabulated spectrum on a wavenumber grid [m^-1] to a wavelength grid.

    Returns ``(wavelength_m, radiance_per_wavelength)`` sorted by increasing
    wavelength; the integral over any band is preserved (up to the quadrature
    rule, since the grid is non-uniform in wavelength).

    Parameters
    ----------
    wavenumber_m : ndarray
        The grid [m-1].
    radiance_per_wavenumber : ndarray
        Values on it [W m-2 sr-1 (m-1)-1], wavenumber on the last axis.

    Returns
    -------
    wavelength_m : ndarray
        The grid [m], ascending.
    radiance_per_wavelength : ndarray
        Values on it [W m-2 sr-1 m-1].
    """
    nu = np.asarray(wavenumber_m, dtype=np.float64)
    lam = 1.0 / nu
    val = wavenumber_to_wavelength_radiance(radiance_per_wavenumber, nu)
    order = np.argsort(lam)
    return lam[order], val[..., order]


def tabulated_wavelength_to_wavenumber(wavelength_m, radiance_per_wavelength):
    """Inverse of :func:`tabulated_wavenumber_to_wavelength`: returns
    ``(wavenumber_m, radiance_per_wavenumber)`` sorted by increasing wavenumber.

    Parameters
    ----------
    wavelength_m : ndarray
        The grid [m].
    radiance_per_wavelength : ndarray
        Values on it [W m-2 sr-1 m-1], wavelength on the last axis.

    Returns
    -------
    wavenumber_m : ndarray
        The grid [m-1], ascending.
    radiance_per_wavenumber : ndarray
        Values on it [W m-2 sr-1 (m-1)-1].
    """
    lam = np.asarray(wavelength_m, dtype=np.float64)
    nu = 1.0 / lam
    val = wavelength_to_wavenumber_radiance(radiance_per_wavelength, lam)
    order = np.argsort(nu)
    return nu[order], val[..., order]


# ----------------------------------------------------------------------------
# Radiometric measures of temperature (section 2.1.4).
# ----------------------------------------------------------------------------
_T_BRACKET = (1e-3, 1e6)  # K, root-finding bracket


def brightness_temperature(radiance, wavelength_m):
    """Blackbody temperature [K] with spectral radiance ``radiance`` [W/(m^2 sr m)]
    at ``wavelength_m`` [m]: the exact inverse of :func:`planck` (section 2.1.4.3).

    Parameters
    ----------
    radiance : float or ndarray
        Spectral radiance [W m-2 sr-1 m-1].
    wavelength_m : float or ndarray
        Wavelength [m].

    Returns
    -------
    float or ndarray
        Brightness temperature [K].
    """
    lam = np.asarray(wavelength_m, dtype=np.float64)
    L = np.asarray(radiance, dtype=np.float64)
    if np.any(L < 0):
        raise ValueError("brightness_temperature: radiance must be >= 0")
    with np.errstate(divide="ignore"):
        out = np.where(L > 0, _C2 / (lam * np.log1p(_C1L / (lam**5 * np.where(L > 0, L, 1.0)))), 0.0)
    return out if out.ndim else float(out)


def true_temperature_from_brightness(brightness_temperature_k, wavelength_m, emissivity):
    """True temperature [K] of a graybody of ``emissivity`` whose brightness
    temperature at ``wavelength_m`` [m] is ``brightness_temperature_k`` [K] (eq. 2.24):
    T = h c / (lambda k ln[eps (exp(h c/(lambda k T_B)) - 1) + 1]).

    Parameters
    ----------
    brightness_temperature_k : float or ndarray
        [K].
    wavelength_m : float or ndarray
        [m].
    emissivity : float or ndarray
        [1], in (0, 1].

    Returns
    -------
    float or ndarray
        True temperature [K].
    """
    lam = np.asarray(wavelength_m, dtype=np.float64)
    tb = np.asarray(brightness_temperature_k, dtype=np.float64)
    eps = np.asarray(emissivity, dtype=np.float64)
    if np.any((eps <= 0) | (eps > 1)):
        raise ValueError("emissivity must be in (0, 1]")
    out = _C2 / (lam * np.log1p(eps * np.expm1(_C2 / (lam * tb))))
    return out if out.ndim else float(out)


def _solve_scalar(fun, target, lo=_T_BRACKET[0], hi=_T_BRACKET[1]):
    """Root of fun(T) = target for monotone increasing fun, in log-space."""
    def g(logt):
        return math.log(max(float(fun(math.exp(logt))), 1e-300)) - math.log(target)
    from scipy import optimize as _opt  # lazy: ~0.1 s to import, which every command's start paid

    r = _opt.brentq(g, math.log(lo), math.log(hi), xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=500)
    return math.exp(r)


def apparent_temperature(band_radiance_value, lo_m, hi_m, photon: bool = False):
    """Apparent (band) temperature [K] (eq. 2.22): the blackbody temperature whose
    in-band radiance over lo_m..hi_m [m] equals ``band_radiance_value``
    [W/(m^2 sr)] (photons/(s m^2 sr) with ``photon=True``).  Root-found.

    Parameters
    ----------
    band_radiance_value : float or ndarray
        In-band radiance [W m-2 sr-1] (or [photons s-1 m-2 sr-1]).
    lo_m, hi_m : float
        The band [m].
    photon : bool
        The radiance is a photon radiance.

    Returns
    -------
    float or ndarray
        Apparent temperature [K].
    """
    vals = np.asarray(band_radiance_value, dtype=np.float64)
    flat = vals.ravel()
    out = np.empty_like(flat)
    for i, v in enumerate(flat):
        if v < 0:
            raise ValueError("apparent_temperature: band radiance must be >= 0")
        out[i] = 0.0 if v == 0 else _solve_scalar(lambda t: band_radiance(t, lo_m, hi_m, photon), v)
    out = out.reshape(vals.shape)
    return out if out.ndim else float(out)


def true_temperature_from_apparent(apparent_temperature_k, lo_m, hi_m, emissivity):
    """True temperature [K] of a graybody of ``emissivity`` with apparent
    temperature ``apparent_temperature_k`` [K] over lo_m..hi_m [m] (eq. 2.22):
    solves eps * L_band(T) = L_band(T_A).

    Parameters
    ----------
    apparent_temperature_k : float or ndarray
        [K].
    lo_m, hi_m : float
        The band [m].
    emissivity : float or ndarray
        [1].

    Returns
    -------
    float or ndarray
        True temperature [K].
    """
    eps = float(emissivity)
    if not 0 < eps <= 1:
        raise ValueError("emissivity must be in (0, 1]")
    return apparent_temperature(np.asarray(band_radiance(apparent_temperature_k, lo_m, hi_m)) / eps, lo_m, hi_m)


def color_temperature(radiance_ratio, wavelength1_m, wavelength2_m, emissivity_ratio=1.0):
    """Colour temperature [K] (eq. 2.25) from the ratio L(lambda1)/L(lambda2) of two
    measured spectral radiances at wavelengths [m] (lambda1 < lambda2).

    ``emissivity_ratio`` = eps(lambda1)/eps(lambda2); with 1 (graybody) the colour
    temperature is the true temperature.  Root-found on the monotone ratio.

    Parameters
    ----------
    radiance_ratio : float or ndarray
        L(lambda1) / L(lambda2) [1].
    wavelength1_m, wavelength2_m : float
        The two wavelengths [m], lambda1 < lambda2.
    emissivity_ratio : float or ndarray
        eps(lambda1) / eps(lambda2) [1].

    Returns
    -------
    float or ndarray
        Colour temperature [K].
    """
    l1, l2 = float(wavelength1_m), float(wavelength2_m)
    if not 0 < l1 < l2:
        raise ValueError("color_temperature: need 0 < wavelength1_m < wavelength2_m")
    vals = np.asarray(radiance_ratio, dtype=np.float64) / float(emissivity_ratio)
    flat = vals.ravel()
    out = np.empty_like(flat)

    def ratio(t):
        # log of L(l1,T)/L(l2,T) computed stably
        x1, x2 = _C2 / (l1 * t), _C2 / (l2 * t)
        return 5 * math.log(l2 / l1) + _log_expm1(x2) - _log_expm1(x1)

    from scipy import optimize as _opt  # lazy: ~0.1 s to import, which every command's start paid

    for i, v in enumerate(flat):
        if not v > 0:
            raise ValueError("color_temperature: radiance ratio must be > 0")
        target = math.log(v)
        out[i] = math.exp(_opt.brentq(lambda lt: ratio(math.exp(lt)) - target, math.log(_T_BRACKET[0] * 10),
                                      math.log(_T_BRACKET[1]), xtol=1e-15, rtol=4 * np.finfo(float).eps,
                                      maxiter=500))
    out = out.reshape(vals.shape)
    return out if out.ndim else float(out)


def _log_expm1(x: float) -> float:
    return x + math.log1p(-math.exp(-x)) if x > 30 else math.log(math.expm1(x))


def radiation_temperature(total_radiance_value):
    """Radiation temperature T_R [K] (eq. 2.21): blackbody temperature with total
    radiance ``total_radiance_value`` [W/(m^2 sr)] = sigma T_R^4 / pi.

    Parameters
    ----------
    total_radiance_value : float or ndarray
        Total radiance [W m-2 sr-1].

    Returns
    -------
    float or ndarray
        Radiation temperature [K].
    """
    L = np.asarray(total_radiance_value, dtype=np.float64)
    if np.any(L < 0):
        raise ValueError("radiation_temperature: radiance must be >= 0")
    out = (np.pi * L / SIGMA) ** 0.25
    return out if out.ndim else float(out)


def true_temperature_from_radiation(radiation_temperature_k, emissivity):
    """True temperature [K] of a graybody: T = T_R / eps^(1/4) (eq. 2.21).

    Parameters
    ----------
    radiation_temperature_k : float or ndarray
        [K].
    emissivity : float or ndarray
        Total emissivity [1].

    Returns
    -------
    float or ndarray
        True temperature [K].
    """
    eps = np.asarray(emissivity, dtype=np.float64)
    if np.any((eps <= 0) | (eps > 1)):
        raise ValueError("emissivity must be in (0, 1]")
    out = np.asarray(radiation_temperature_k, dtype=np.float64) / eps**0.25
    return out if out.ndim else float(out)


def wien_peak_wavelength(temperature_k):
    """Wavelength [m] of peak spectral radiance per unit wavelength (eq. 2.15),
    b/T with b = scipy.constants.Wien (2.8977719e-3 m K).

    Parameters
    ----------
    temperature_k : float or ndarray
        Temperature [K].

    Returns
    -------
    float or ndarray
        The peak wavelength [m].
    """
    return WIEN_B / np.asarray(temperature_k, dtype=np.float64)
