"""Radiometry core against closed forms, published values and independent quadrature."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import constants as sc
from scipy import integrate, optimize

from mitsuba_ir.physics import radiometry as R

BANDS = {"mwir": (3.4e-6, 4.2e-6), "lwir": (8.5e-6, 12e-6)}


def quad_band(t, lo, hi, photon=False):
    """Independent adaptive quadrature of planck over [lo, hi]."""
    val, err = integrate.quad(lambda lam: R.planck(lam, t, photon), lo, hi, epsabs=0, epsrel=1e-13, limit=200)
    return val


# --- Planck ---------------------------------------------------------------
def test_planck_closed_form_point():
    lam, t = 10e-6, 300.0
    ref = 2 * sc.h * sc.c**2 / lam**5 / (math.exp(sc.h * sc.c / (lam * sc.k * t)) - 1)
    assert R.planck(lam, t) == pytest.approx(ref, rel=1e-14)
    refq = 2 * sc.c / lam**4 / (math.exp(sc.h * sc.c / (lam * sc.k * t)) - 1)
    assert R.planck(lam, t, photon=True) == pytest.approx(refq, rel=1e-14)
    # photon = energy / (h c / lambda)
    assert R.planck(lam, t, True) == pytest.approx(R.planck(lam, t) * lam / (sc.h * sc.c), rel=1e-14)


def test_planck_zero_temperature_and_overflow_are_exact_zero():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = R.planck(np.array([1e-7, 1e-6, 1e-5]), np.array([0.0, 1.0, 0.0]))
        assert np.all(out == 0.0)
        assert R.planck(1e-7, 1e-3, photon=True) == 0.0


def test_planck_rayleigh_jeans_limit():
    lam, t = 1e-2, 3000.0  # h c / (lambda k T) ~ 5e-4
    rj = 2 * sc.c * sc.k * t / lam**4
    assert R.planck(lam, t) == pytest.approx(rj, rel=3e-4)


def test_planck_broadcasts():
    lam = np.linspace(3e-6, 5e-6, 7)[:, None]
    t = np.array([300.0, 800.0])[None, :]
    out = R.planck(lam, t)
    assert out.shape == (7, 2)
    assert out[3, 1] == pytest.approx(R.planck(lam[3, 0], 800.0), rel=1e-15)


def test_planck_rejects_bad_input():
    with pytest.raises(ValueError, match="wavelength_m"):
        R.planck(-1e-6, 300)
    with pytest.raises(ValueError, match="temperature_k"):
        R.planck(1e-6, -1)


@settings(max_examples=200, deadline=None)
@given(st.floats(1e-7, 1e-3), st.floats(0.0, 1e5), st.floats(0.0, 1e5))
def test_planck_property_finite_nonneg_monotone(lam, t1, t2):
    a, b = sorted((t1, t2))
    la, lb = R.planck(lam, a), R.planck(lam, b)
    qa, qb = R.planck(lam, a, True), R.planck(lam, b, True)
    for v in (la, lb, qa, qb):
        assert math.isfinite(v) and v >= 0.0
    assert lb >= la and qb >= qa


# --- in-band radiance ------------------------------------------------------
@pytest.mark.parametrize("t, band, ref", [
    (300.0, "mwir", 0.42459272), (800.0, "mwir", 1059.3050),
    (300.0, "lwir", 33.835129), (800.0, "lwir", 808.16231),
])
def test_band_radiance_known_values(t, band, ref):
    # references are given to 8 significant figures
    assert R.band_radiance(t, *BANDS[band]) == pytest.approx(ref, rel=5e-8)


@pytest.mark.parametrize("photon", [False, True])
@pytest.mark.parametrize("t", [50.0, 200.0, 300.0, 800.0, 3000.0, 1e5])
@pytest.mark.parametrize("band", [(3.4e-6, 4.2e-6), (8.5e-6, 12e-6), (1e-7, 1e-6), (1e-4, 1e-3), (3.99e-6, 4.01e-6)])
def test_band_radiance_matches_quadrature(t, band, photon):
    ref = quad_band(t, *band, photon=photon)
    if ref < 1e-250:
        pytest.skip("integrand underflows")
    assert R.band_radiance(t, *band, photon=photon) == pytest.approx(ref, rel=1e-9)


def test_band_radiance_additive_and_vectorised():
    t = np.array([250.0, 600.0, 1500.0])
    whole = R.band_radiance(t, 3e-6, 12e-6)
    parts = R.band_radiance(t, 3e-6, 5e-6) + R.band_radiance(t, 5e-6, 12e-6)
    np.testing.assert_allclose(whole, parts, rtol=1e-13)


def test_band_radiance_zero_temperature():
    assert R.band_radiance(0.0, 3.4e-6, 4.2e-6) == 0.0


@pytest.mark.parametrize("t", [300.0, 1000.0, 3000.0])
def test_stefan_boltzmann_limit(t):
    # independent: numeric integral of planck over 0.1-1000 um on log-spaced segments
    edges = np.geomspace(1e-7, 1e-3, 41)
    num = sum(quad_band(t, a, b) for a, b in zip(edges[:-1], edges[1:]))
    sb = sc.Stefan_Boltzmann * t**4 / math.pi
    # the truncated tails (< 0.1 um, > 1000 um) hold x^3/3 / (pi^4/15) of the total, x = hc/(1 mm k T)
    x = sc.h * sc.c / (1e-3 * sc.k * t)
    tail = (x**3 / 3 - x**4 / 8 + x**5 / 60) / (math.pi**4 / 15)
    assert num == pytest.approx(sb * (1 - tail), rel=1e-7)
    assert R.band_radiance(t, 0.0, np.inf) == pytest.approx(sb, rel=1e-13)
    assert R.band_radiance(t, 1e-7, 1e-3) == pytest.approx(num, rel=1e-9)


@pytest.mark.parametrize("t", [200.0, 300.0, 800.0, 3000.0])
def test_wien_peak(t):
    res = optimize.minimize_scalar(lambda lam: -R.planck(lam * 1e-6, t), bracket=(0.5 * 2897.77 / t, 2897.77 / t, 2 * 2897.77 / t), tol=1e-12)
    assert res.x * 1e-6 == pytest.approx(2897.77e-6 / t, rel=1e-5)
    assert R.wien_peak_wavelength(t) == pytest.approx(res.x * 1e-6, rel=1e-7)


# --- wavenumber <-> wavelength -------------------------------------------
def test_wavenumber_conversion_against_planck_in_wavenumber():
    t, lam = 500.0, 4e-6
    nu = 1 / lam
    # Planck per unit wavenumber (m^-1): 2 h c^2 nu^3 / (exp(h c nu / k T) - 1)
    l_nu = 2 * sc.h * sc.c**2 * nu**3 / math.expm1(sc.h * sc.c * nu / (sc.k * t))
    assert R.wavenumber_to_wavelength_radiance(l_nu, nu) == pytest.approx(R.planck(lam, t), rel=1e-13)
    assert R.wavelength_to_wavenumber_radiance(R.planck(lam, t), lam) == pytest.approx(l_nu, rel=1e-13)


def test_tabulated_conversion_round_trip_and_band_integral():
    nu = np.linspace(1 / 4.2e-6, 1 / 3.4e-6, 4001)  # m^-1
    l_nu = 2 * sc.h * sc.c**2 * nu**3 / np.expm1(sc.h * sc.c * nu / (sc.k * 800.0))
    lam, l_lam = R.tabulated_wavenumber_to_wavelength(nu, l_nu)
    assert np.all(np.diff(lam) > 0)
    np.testing.assert_allclose(l_lam, R.planck(lam, 800.0), rtol=1e-12)
    # the band integral is preserved
    assert np.trapezoid(l_lam, lam) == pytest.approx(np.trapezoid(l_nu, nu), rel=1e-6)
    assert np.trapezoid(l_lam, lam) == pytest.approx(R.band_radiance(800.0, 3.4e-6, 4.2e-6), rel=1e-6)
    nu2, l_nu2 = R.tabulated_wavelength_to_wavenumber(lam, l_lam)
    np.testing.assert_allclose(nu2, nu, rtol=1e-14)
    np.testing.assert_allclose(l_nu2, l_nu, rtol=1e-12)


# --- temperature inversions -----------------------------------------------
TEMPS = np.array([200.0, 250.0, 300.0, 500.0, 800.0, 1200.0, 2000.0, 3000.0])


def test_brightness_temperature_round_trip():
    for lam in (4e-6, 10e-6):
        tb = R.brightness_temperature(R.planck(lam, TEMPS), lam)
        np.testing.assert_allclose(tb, TEMPS, atol=1e-6, rtol=0)


def test_true_temperature_from_brightness_round_trip():
    for eps in (0.3, 0.88):
        for lam in (4e-6, 10e-6):
            tb = R.brightness_temperature(eps * R.planck(lam, TEMPS), lam)
            assert np.all(tb < TEMPS)
            np.testing.assert_allclose(R.true_temperature_from_brightness(tb, lam, eps), TEMPS, atol=1e-6, rtol=0)


@pytest.mark.parametrize("band", list(BANDS))
def test_apparent_temperature_round_trip(band):
    lo, hi = BANDS[band]
    ta = R.apparent_temperature(R.band_radiance(TEMPS, lo, hi), lo, hi)
    np.testing.assert_allclose(ta, TEMPS, atol=1e-6, rtol=0)
    # graybody: eps * L_band(T) -> T_A -> true T
    eps = 0.5
    ta = R.apparent_temperature(eps * R.band_radiance(TEMPS, lo, hi), lo, hi)
    np.testing.assert_allclose(R.true_temperature_from_apparent(ta, lo, hi, eps), TEMPS, atol=1e-6, rtol=0)


def test_color_temperature_round_trip_and_graybody_invariance():
    l1, l2 = 3.6e-6, 4.0e-6
    for t in TEMPS:
        ratio = R.planck(l1, t) / R.planck(l2, t)
        assert R.color_temperature(ratio, l1, l2) == pytest.approx(t, abs=1e-6)
        # a graybody's emissivity cancels in the ratio
        assert R.color_temperature(0.4 * R.planck(l1, t) / (0.4 * R.planck(l2, t)), l1, l2) == pytest.approx(t, abs=1e-6)
        # selective emitter: known emissivity ratio restores T
        ratio_sel = 0.7 * R.planck(l1, t) / (0.5 * R.planck(l2, t))
        assert R.color_temperature(ratio_sel, l1, l2, emissivity_ratio=0.7 / 0.5) == pytest.approx(t, abs=1e-6)


def test_radiation_temperature_round_trip():
    tr = R.radiation_temperature(R.total_radiance(TEMPS))
    np.testing.assert_allclose(tr, TEMPS, atol=1e-6, rtol=0)
    eps = 0.6
    tr = R.radiation_temperature(eps * R.total_radiance(TEMPS))
    np.testing.assert_allclose(R.true_temperature_from_radiation(tr, eps), TEMPS, atol=1e-6, rtol=0)


def test_photon_total_radiance_matches_band_integral():
    for t in (300.0, 800.0):
        assert R.band_radiance(t, 0.0, np.inf, photon=True) == pytest.approx(R.total_radiance(t, photon=True), rel=1e-13)


def test_constants_are_codata():
    assert R.H is sc.h and R.C is sc.c and R.K_B is sc.k
    assert R.SIGMA == pytest.approx(2 * math.pi**5 * sc.k**4 / (15 * sc.h**3 * sc.c**2), rel=1e-9)


def test_band_radiance_rejects_empty_reversed_and_negative_bands():
    """Found by mutation testing (docs/mutation.md): each check must hold on its own."""
    for lo, hi in ((4e-6, 4e-6), (4e-6, 3e-6), (-1e-6, 4e-6)):
        with pytest.raises(ValueError):
            R.band_radiance(300.0, lo, hi)
    with pytest.raises(ValueError):
        R.band_radiance(-1.0, 3e-6, 4e-6)


@pytest.mark.parametrize("t", [40.0, 120.0, 300.0])
def test_temperature_inverses_hold_for_faint_radiance_and_reject_negative(t):
    """Inverses of planck / band_radiance / total radiance at low temperature, where the radiance is far below
    1 in SI units (B(4 um, 40 K) ~ 1e-14 W/(m^2 sr m)); and negative radiance is refused.  Found by mutation
    testing (docs/mutation.md): "L > 1" for "L > 0" survived every test."""
    lam = 4e-6
    assert R.brightness_temperature(R.planck(lam, t), lam) == pytest.approx(t, rel=1e-10)
    assert R.apparent_temperature(R.band_radiance(t, 3.4e-6, 4.2e-6), 3.4e-6, 4.2e-6) == pytest.approx(t, rel=1e-8)
    assert R.radiation_temperature(sc.Stefan_Boltzmann * t**4 / math.pi) == pytest.approx(t, rel=1e-12)
    ratio = R.planck(3.5e-6, t) / R.planck(4.5e-6, t)
    assert R.color_temperature(ratio, 3.5e-6, 4.5e-6) == pytest.approx(t, rel=1e-8)
    for f in (lambda: R.brightness_temperature(-1.0, lam), lambda: R.radiation_temperature(-1.0)):
        with pytest.raises(ValueError):
            f()


def test_planck_temperature_derivative_against_central_differences():
    """dB/dT in closed form against a central difference of planck itself (h = 1e-5 T: truncation (x h/T)^2/6 < 1e-7 for x <= 72), from
    the Wien to the Rayleigh-Jeans side; 0 at 0 K, NaN propagates."""
    from mitsuba_ir.physics.radiometry import planck, planck_dT

    lam = np.array([1e-6, 3.8e-6, 10e-6, 100e-6])[:, None]
    T = np.array([200.0, 300.0, 800.0, 2000.0])[None, :]
    h = 1e-5 * T
    fd = (planck(lam, T + h) - planck(lam, T - h)) / (2 * h)
    np.testing.assert_allclose(planck_dT(lam, T), fd, rtol=1e-6)
    # Rayleigh-Jeans limit: dB/dT -> 2 c k / lambda^4
    import scipy.constants as C

    assert planck_dT(1.0, 5000.0) == pytest.approx(2 * C.c * C.k / 1.0**4, rel=1e-4)
    assert planck_dT(4e-6, 0.0) == 0.0 and np.isnan(planck_dT(4e-6, np.nan))
