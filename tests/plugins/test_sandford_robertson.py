"""Sandford-Robertson model: normalisation integrals (float64 reference), errata, and the
Mitsuba plugin's eval/pdf/sample (float32) against the reference."""
import math

import drjit as dr
import numpy as np
import pytest
from scipy import integrate

from mitsuba_ir.physics import sandford_robertson as S

xp = S.NP
# appendix A parameter sets: (eps, rho_d, b, e)
BARE_AL = (0.11, 0.02, 0.05, 0.0042)
WHITE_PAINT = (0.88, 0.05, 0.08, 0.012)
ANGLES = [0.0, 30.0, 60.0, 80.0, 89.0]


def hemispherical_emissivity(eps, b):
    Gb = S.G(b)
    val, _ = integrate.quad(lambda c: 2 * S.directional_emissivity(xp, eps, b, Gb, c) * c, 0, 1, epsabs=0, epsrel=1e-12)
    return val


def diffuse_albedo(rho_d, b, cos_i):
    Gb = S.G(b)
    val, _ = integrate.quad(lambda c: 2 * np.pi * S.diffuse_brdf(xp, rho_d, b, Gb, cos_i, c) * c, 0, 1,
                            epsabs=0, epsrel=1e-12)
    return val


def specular_lobe_integral(e, theta_i_deg, printed_cos=False):
    """int f_s cos(theta_r) dw_r / rho_spec(theta_i) of the thesis' (non-reciprocal) lobe,
    :func:`S.specular_brdf`, without cutoff.

    Computed in half-vector space (dw_r = 4 (w_i . m) dw_m) with the GGX measure
    D cos(theta_m) dw_m = dt dphi/(2 pi), tan^2 theta_m = e^2 t/(1-t), on the exact region
    where the mirror direction is above the horizon.  ``printed_cos`` uses the printed
    A.10 (1/cos theta_i instead of 1/cos theta_r)."""
    ti = math.radians(theta_i_deg)
    si, ci = math.sin(ti), math.cos(ti)

    psi_gl, w_gl = np.polynomial.legendre.leggauss(200)

    def inner(phi):
        delta = math.atan2(si * math.cos(phi), ci)
        th_max = 0.5 * (delta + math.pi / 2)
        tmax = 1.0 if th_max >= math.pi / 2 else math.tan(th_max) ** 2 / (e * e + math.tan(th_max) ** 2)
        # t = sin^2(psi) removes the sqrt(t) end-point behaviour; 200-point Gauss-Legendre in psi
        pmax = math.asin(math.sqrt(tmax))
        psi = 0.5 * pmax * (psi_gl + 1)
        t = np.sin(psi) ** 2
        # the module's thesis-form lobe S.specular_brdf (rho_spec = 1: eps = rho_d = 0, b = 0),
        # times cos(theta_r) dw_r / (D cos(theta_m) dw_m) = cos_r 4 (w_i . m) / (D cos_m)
        tan_m = e * np.sqrt(t / (1 - t))
        cos_m = 1 / np.sqrt(1 + tan_m * tan_m)
        sin_m = tan_m * cos_m
        dot = (si * math.cos(phi) * tan_m + ci) * cos_m  # w_i . m
        cos_r = 2 * dot * cos_m - ci
        fs = S.specular_brdf(xp, 0.0, 0.0, 0.0, e, 1.0, ci, cos_r, cos_m**2, sin_m**2, cutoff=False)
        val = fs * cos_r * 4 * dot / (S.ggx_D(xp, e, cos_m**2, sin_m**2) * cos_m)
        if printed_cos:  # f_s^printed cos_r = f_s cos_r * cos_r / cos_i
            val = val * cos_r / ci
        return float(np.sum(val * np.sin(2 * psi) * w_gl) * 0.5 * pmax)

    # symmetric in phi: 2 x int_0^pi, refined towards phi = 0 where the lobe meets the horizon
    total = 2 * integrate.quad(inner, 0, math.pi, points=[1e-3, 1e-2, 0.1], epsabs=1e-11, epsrel=1e-10,
                               limit=400)[0] / (2 * math.pi)
    return total


# --- closed-form properties -------------------------------------------------------------
def test_G_limits_and_series_continuity():
    assert S.G(0.0) == 1.0
    assert S.G(1.0) == pytest.approx(0.5, rel=1e-15)
    # series branch (a < 0.05) joins the closed form
    b = math.sqrt(1 - 0.05)
    lo, hi = S.G(b * (1 - 1e-9)), S.G(b * (1 + 1e-9))
    assert lo == pytest.approx(hi, rel=1e-8)
    a = 1 - b * b
    assert S.G(b) == pytest.approx((a + b * b * math.log(b * b)) / a**2, rel=1e-12)
    # small b: G -> 1 + b^2 ln b^2 + O(b^2)
    assert S.G(1e-4) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("params", [BARE_AL, WHITE_PAINT], ids=["bare_al", "white_paint"])
def test_hemispherical_emissivity_returns_eps(params):
    eps, rho_d, b, e = params
    assert hemispherical_emissivity(eps, b) == pytest.approx(eps, rel=1e-10)


def test_printed_G_breaks_hemispherical_emissivity():
    # erratum A.3: with the printed sign the integral is eps G/G_printed, 3% low for b = 0.05
    eps, _, b, _ = BARE_AL
    Gb = S.G_printed(b)
    val, _ = integrate.quad(lambda c: 2 * eps * S.g(xp, b, c) / Gb * c, 0, 1)
    assert abs(val / eps - 1) > 0.02
    assert val / eps == pytest.approx(S.G(b) / S.G_printed(b), rel=1e-10)


@pytest.mark.parametrize("params", [BARE_AL, WHITE_PAINT], ids=["bare_al", "white_paint"])
@pytest.mark.parametrize("theta_i", ANGLES)
def test_lobe_normalisation_and_energy_balance(params, theta_i):
    eps, rho_d, b, e = params
    Gb = S.G(b)
    ci = math.cos(math.radians(theta_i))
    # diffuse lobe returns rho_d g(theta_i)/G(b)
    rd = diffuse_albedo(rho_d, b, ci)
    assert rd == pytest.approx(rho_d * float(S.g(xp, b, ci)) / Gb, rel=1e-10)
    # specular lobe returns rho_spec(theta_i)
    # (at 89 deg the horizon cuts the lobe and the nested quadrature reaches ~1e-5)
    assert specular_lobe_integral(e, theta_i) == pytest.approx(1.0, abs=1e-6 if theta_i < 85 else 2e-5)
    # eps(theta) + rho_d(theta) + rho_spec(theta) = 1 without the cutoff
    rs = float(S.rho_spec(xp, eps, rho_d, b, Gb, ci))
    assert rs > 0
    assert float(S.directional_emissivity(xp, eps, b, Gb, ci)) + rd + rs == pytest.approx(1.0, abs=1e-10)


@pytest.mark.parametrize("e", [0.05, 0.3, 1.0, 3.0])
def test_H_identity_for_broad_lobes(e):
    for th in (0.0, 45.0, 85.0):
        assert specular_lobe_integral(e, th) == pytest.approx(1.0, abs=2e-6)
    # stable form equals the printed A.13 (scaled by e^2) where the latter is well conditioned
    c = np.linspace(0, 1, 11)
    np.testing.assert_allclose(S.H_tilde(xp, e, c), e * e * S.H_printed(e, c), rtol=1e-12)


def test_printed_A10_cosine_breaks_normalisation():
    # erratum A.10: with 1/cos(theta_i) the lobe does not integrate to rho_spec
    assert abs(specular_lobe_integral(0.3, 60.0, printed_cos=True) - 1.0) > 0.01
    assert specular_lobe_integral(0.3, 60.0, printed_cos=False) == pytest.approx(1.0, abs=2e-6)


def test_h_is_scaled_ggx():
    e = 0.012
    beta = np.linspace(0, 1.2, 50)
    h = 1.0 / (e**2 * np.cos(beta) ** 2 + np.sin(beta) ** 2) ** 2  # eq. A.12
    D = S.ggx_D(xp, e, np.cos(beta) ** 2, np.sin(beta) ** 2)
    np.testing.assert_allclose(h, np.pi / e**2 * D, rtol=1e-12)


def test_validate_rejects_outside_physical_box():
    with pytest.raises(ValueError, match="b must be in"):
        S.validate(0.1, 0.1, 1.5, 0.01)
    with pytest.raises(ValueError, match="emissivity"):
        S.validate(-0.1, 0.1, 0.1, 0.01)
    with pytest.raises(ValueError, match="e \\(specular lobe width\\)"):
        S.validate(0.1, 0.1, 0.1, 0.0)
    with pytest.raises(ValueError, match="exceeds G"):
        S.validate(0.9, 0.1, 0.05, 0.01)  # blackbody corner needs b = 0
    assert S.validate(1.0, 0.0, 0.0, 0.01) == 1.0


# --- figure A.7 ---------------------------------------------------------------------------
def figure_a7(G_fn, view_angle_deg=61.6, n=20001):
    """Total BRDF of bare Al across the missile body (x = r sin(phi), r = 0.5 m).

    View direction ``view_angle_deg`` below the horizontal (the 61.6 deg observation
    elevation); source horizontal from the observer's azimuth (the ABL, target and
    observer are coplanar, the ABL at nearly the target's altitude)."""
    eps, rho_d, b, e = BARE_AL
    Gb = G_fn(b)
    x = np.linspace(-0.5, 0.5, n)[1:-1]
    phi = np.arcsin(x / 0.5)
    el = math.radians(view_angle_deg)
    n_vec = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)])
    o = np.array([math.cos(el), 0.0, -math.sin(el)])  # towards the observer
    s = np.array([1.0, 0.0, 0.0])  # towards the source
    cr = o @ n_vec
    ci = s @ n_vec
    m = (o + s) / np.linalg.norm(o + s)
    cm = m @ n_vec
    f = S.diffuse_brdf(xp, rho_d, b, Gb, ci, cr) + S.specular_brdf(
        xp, eps, rho_d, b, e, Gb, ci, cr, cm**2, 1 - cm**2, cutoff=True)
    return x, f


def test_figure_a7_mean_brdf():
    """Figure A.7: the total BRDF of bare Al "stays reasonably constant across the central 90 %
    of the missile body with a mean value of 6.07e-3" 1/sr.

    That number is reproduced (0.1 %) by the *printed* G(b) of eq. A.3.  With the corrected
    G(b) the diffuse lobe, which scales as 1/G^2, is higher by (G_printed/G)^2 = 1.062:
    6.44e-3.  We keep the consistent model and document the difference."""
    x, f_printed = figure_a7(S.G_printed)
    central = np.abs(x) < 0.45
    assert f_printed[central].mean() == pytest.approx(6.07e-3, rel=2e-3)
    _, f = figure_a7(S.G)
    ratio = (S.G_printed(0.05) / S.G(0.05)) ** 2
    assert f[central].mean() / f_printed[central].mean() == pytest.approx(ratio, rel=1e-3)  # specular ~2e-4
    assert f[central].mean() == pytest.approx(6.44e-3, rel=2e-3)
    # nearly constant over the central 90 % of the body, dropping at the edges
    assert np.ptp(f[central]) / f[central].mean() < 0.1
    assert f[0] < 0.5 * f.mean()


# --- the Mitsuba plugin ----------------------------------------------------------------------
def _bsdf(mi, eps=0.11, rho_d=0.02, b=0.05, e=0.05, cutoff=True):
    return mi.load_dict({"type": "sandford_robertson", "emissivity": eps, "diffuse_reflectivity": rho_d,
                         "b": b, "e": e, "cutoff": cutoff})


def _si(mi, wi):
    n = dr.width(wi)
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wavelengths = dr.full(mi.Spectrum, 4000.0, n)
    si.wi = wi
    return si


def _dirs(mi, rng, n):
    u = rng.random((2, n))
    return mi.warp.square_to_uniform_hemisphere(mi.Point2f(u[0], u[1]))


@pytest.mark.parametrize("mode", ["Radiance", "Importance"])
def test_plugin_sample_weight_equals_eval_over_pdf(mi_spectral, mode):
    mi = mi_spectral
    bsdf = _bsdf(mi, e=0.1)
    rng = np.random.default_rng(2)
    n = 20000
    wi = _dirs(mi, rng, n)
    ctx = mi.BSDFContext(getattr(mi.TransportMode, mode))
    si = _si(mi, wi)
    bs, w = bsdf.sample(ctx, si, mi.Float(rng.random(n)), mi.Point2f(rng.random(n), rng.random(n)))
    val, pdf = bsdf.eval_pdf(ctx, si, bs.wo)
    ok = np.array(pdf) > 1e-3
    np.testing.assert_allclose(np.array(w[0])[ok], (np.array(val[0]) / np.array(pdf))[ok], rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(np.array(bs.pdf)[ok], np.array(pdf)[ok], rtol=1e-4)


@pytest.mark.parametrize("theta_i", [0.0, 30.0, 60.0, 80.0])
def test_plugin_albedo_is_one_minus_directional_emissivity(mi_spectral, theta_i):
    """Importance mode: the mean sample weight is the directional-hemispherical reflectance
    rho_d(theta_i) + rho_spec(theta_i) = 1 - eps(theta_i) (no cutoff)."""
    mi = mi_spectral
    eps, rho_d, b, e = 0.3, 0.2, 0.3, 0.1
    bsdf = _bsdf(mi, eps, rho_d, b, e, cutoff=False)
    n = 2_000_000
    t = math.radians(theta_i)
    wi = mi.Vector3f(dr.full(mi.Float, math.sin(t), n), 0.0, math.cos(t))
    rng = np.random.default_rng(3)
    ctx = mi.BSDFContext(mi.TransportMode.Importance)
    _, w = bsdf.sample(ctx, _si(mi, wi), mi.Float(rng.random(n)), mi.Point2f(rng.random(n), rng.random(n)))
    albedo = float(dr.mean(w[0])[0])
    expected = 1 - float(S.directional_emissivity(xp, eps, b, S.G(b), math.cos(t)))
    assert albedo == pytest.approx(expected, abs=3e-3)


@pytest.mark.parametrize("e", [0.05, 0.3])
@pytest.mark.parametrize("theta_i", [0.0, 30.0, 60.0, 80.0])
def test_plugin_chi2(mi_spectral, e, theta_i, tmp_path, monkeypatch):
    """sample()/pdf() agreement.  For e = 0.05 the harness needs res 301 x ires 8 to resolve
    the lobe; built-in roughconductor (GGX, alpha 0.05) fails at the default 101 x 4 too."""
    monkeypatch.chdir(tmp_path)  # a failing run writes chi2_data.py into the working directory
    from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain

    t = math.radians(theta_i)
    extra = (f'<float name="emissivity" value="0.3"/><float name="diffuse_reflectivity" value="0.2"/>'
             f'<float name="b" value="0.1"/><float name="e" value="{e}"/>')
    sample_func, pdf_func = BSDFAdapter("sandford_robertson", extra, wi=[math.sin(t), 0, math.cos(t)])
    chi2 = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_func, pdf_func=pdf_func,
                         sample_dim=3, res=301 if e < 0.1 else 201, ires=8)
    assert chi2.run(), chi2.messages


def test_plugin_delta_mirror_for_tiny_e(mi_spectral):
    mi = mi_spectral
    bsdf = _bsdf(mi, eps=0.1, rho_d=0.0, b=0.0, e=1e-5)
    assert mi.has_flag(bsdf.flags(), mi.BSDFFlags.DeltaReflection)
    t = math.radians(40)
    wi = mi.Vector3f(math.sin(t), 0.0, math.cos(t))
    bs, w = bsdf.sample(mi.BSDFContext(), _si(mi, wi), mi.Float(0.5), mi.Point2f(0.3, 0.7))
    assert np.allclose(np.array(bs.wo).ravel(), [-math.sin(t), 0, math.cos(t)], atol=1e-6)
    assert float(w[0][0]) == pytest.approx(0.9, rel=1e-5)  # rho_spec = 1 - eps (b = 0, no diffuse)


def test_plugin_skips_zero_lobes(mi_spectral):
    mi = mi_spectral
    lam = _bsdf(mi, eps=0.7, rho_d=0.3, b=0.0)  # rho_spec = 0: no glossy lobe
    assert not mi.has_flag(lam.flags(), mi.BSDFFlags.GlossyReflection)
    assert mi.has_flag(lam.flags(), mi.BSDFFlags.DiffuseReflection)
    mirror = _bsdf(mi, eps=0.5, rho_d=0.0, b=0.0)
    assert not mi.has_flag(mirror.flags(), mi.BSDFFlags.DiffuseReflection)


@pytest.mark.slow
def test_plugin_float32_stable_over_parameter_box(mi_spectral):
    mi = mi_spectral
    rng = np.random.default_rng(4)
    n = 5000
    wi, wo = _dirs(mi, rng, n), _dirs(mi, rng, n)
    # include exact grazing and normal directions
    wi = mi.Vector3f(dr.select(dr.arange(mi.UInt32, n) < 10, mi.Vector3f(1, 0, 0), wi))
    for mode in (mi.TransportMode.Radiance, mi.TransportMode.Importance):
        for b in (0.0, 1e-3, 0.5, 0.999, 1.0):
            for e in (2e-4, 1e-3, 0.0042, 1.0, 10.0):
                Gb = S.G(b)
                bsdf = _bsdf(mi, eps=0.2 * Gb, rho_d=0.2 * Gb, b=b, e=e)
                ctx = mi.BSDFContext(mode)
                si = _si(mi, wi)
                val, pdf = bsdf.eval_pdf(ctx, si, wo)
                bs, w = bsdf.sample(ctx, si, mi.Float(rng.random(n)), mi.Point2f(rng.random(n), rng.random(n)))
                for arr in (val[0], pdf, w[0]):
                    a = np.array(arr)
                    assert np.all(np.isfinite(a)) and np.all(a >= 0), (b, e, mode)


def test_plugin_rejects_bad_parameters(mi_spectral):
    mi = mi_spectral
    with pytest.raises(Exception, match="exceeds G"):
        _bsdf(mi, eps=1.0, rho_d=0.0, b=0.05)
    with pytest.raises(Exception, match="b must be in"):
        _bsdf(mi, b=1.2)


def test_plugin_traverse_updates_without_recompiling(mi_spectral):
    mi = mi_spectral
    bsdf = _bsdf(mi, e=0.05)
    params = mi.traverse(bsdf)
    assert {"b", "e"} <= set(params.keys())
    params["b"] = 0.2
    params.update()
    assert bsdf.G_b == pytest.approx(S.G(0.2), rel=1e-7)  # b is stored in float32
