"""Second law and Kirchhoff's law for the Sandford-Robertson BSDF + thermal emitter pair.

Independent references: a lobe-centred quadrature of the plugin's own eval over outgoing
directions (tests/_kirchhoff.py; no half-vectors, no tables), Mitsuba's Monte Carlo sampler
(both transport modes), Mitsuba's built-in ``roughconductor`` (GGX, separable Smith), Mitsuba's
``blackbody`` spectrum for the enclosure, and the thesis' closed form eps g(b, theta)/G(b)
(eq. A.1) without the cutoff."""
import math

import numpy as np
import pytest
from _kirchhoff import emitted_over_planck, plugin_reflectance, sample_albedo, surface

from mitsuba_ir.physics import sandford_robertson as S

xp = S.NP
# (b, e) over the parameter box: smooth metal, the thesis' bare aluminium, broad lobes
BOX = [(0.0, 0.0042), (0.05, 0.0042), (0.3, 0.1), (1.0, 1.0), (0.5, 3.0)]
MUS = [1.0, 0.5, 0.05, 1e-3]


def _sr(b, e, cutoff, eps_frac=0.3, rho_frac=0.2):
    Gb = S.G(b)
    return {"type": "sandford_robertson", "emissivity": eps_frac * Gb, "diffuse_reflectivity": rho_frac * Gb,
            "b": b, "e": e, "cutoff": cutoff}


@pytest.mark.parametrize("cutoff", [False, True], ids=["nocut", "cutoff"])
@pytest.mark.parametrize("b,e", BOX)
def test_reflectance_plus_emissivity_is_one_by_quadrature(mi_spectral, b, e, cutoff):
    """Isothermal enclosure by quadrature: R(theta) + eps'(theta) = 1 at every viewing angle
    (to 1e-3; measured <= 3.5e-4, the test quadrature's own error at grazing); without the
    cutoff eps'(theta) is the thesis' eps g/G (A.1) and R = rho_d(theta) + rho_spec(theta)."""
    mi = mi_spectral
    d = _sr(b, e, cutoff)
    shape, bsdf, em = surface(mi, d)
    for mu in MUS:
        R = plugin_reflectance(mi, bsdf, mu)
        E = emitted_over_planck(mi, em, mu)
        assert R + E == pytest.approx(1.0, abs=1e-3), (mu, R, E)
        eps_a1 = float(S.directional_emissivity(xp, d["emissivity"], b, S.G(b), mu))
        if not cutoff:
            assert E == pytest.approx(eps_a1, abs=2e-5), mu
        else:
            assert E >= eps_a1 - 2e-5  # the cutoff only removes reflectance
        assert R <= 1.0 - eps_a1 + 1e-3  # second law: never above 1 - eps(theta)


@pytest.mark.parametrize("mode", ["Radiance", "Importance"])
@pytest.mark.parametrize("b,e,cutoff", [(0.05, 0.0042, True), (0.3, 0.1, False), (1.0, 1.0, True), (0.0, 0.3, False)])
def test_reciprocity(mi_spectral, mode, b, e, cutoff):
    """f(w_i, w_o) = f(w_o, w_i) to 1e-6 (float32), in both transport modes."""
    mi = mi_spectral
    from _kirchhoff import _si

    bsdf = mi.load_dict(_sr(b, e, cutoff))
    rng = np.random.default_rng(5)
    n = 20000
    # pairs near the mirror configuration (where a narrow lobe is non-zero) and random ones
    th = np.arccos(rng.random(n))
    ph = rng.random(n) * 2 * np.pi
    wi = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    jitter = rng.normal(scale=3 * e, size=(3, n))
    wo = np.stack([-wi[0], -wi[1], wi[2]]) + np.where(rng.random(n) < 0.5, jitter, rng.normal(size=(3, n)))
    wo[2] = np.abs(wo[2])
    wo /= np.linalg.norm(wo, axis=0)
    ctx = mi.BSDFContext(getattr(mi.TransportMode, mode))
    A = mi.Vector3f(wi.astype(np.float32))
    B = mi.Vector3f(wo.astype(np.float32))
    f_ab = np.array(bsdf.eval(ctx, _si(mi, A, n), B)[0], np.float64) / np.array(B.z, np.float64)
    f_ba = np.array(bsdf.eval(ctx, _si(mi, B, n), A)[0], np.float64) / np.array(A.z, np.float64)
    ok = (f_ab > 1e-6) & (np.array(A.z) > 1e-3) & (np.array(B.z) > 1e-3)
    assert ok.sum() > 1000
    np.testing.assert_allclose(f_ab[ok], f_ba[ok], rtol=1e-6)
    # the NumPy form of the lobe is symmetric to rounding
    Gb, tab = S.G(b), S.lobe_tables(b, e).packed(cutoff)
    m = (wi + wo) / np.linalg.norm(wi + wo, axis=0)
    f1 = S.reciprocal_specular_brdf(xp, 0.3 * Gb, 0.2 * Gb, b, e, Gb, tab, wi[2], wo[2], m[2] ** 2, 1 - m[2] ** 2, cutoff)
    f2 = S.reciprocal_specular_brdf(xp, 0.3 * Gb, 0.2 * Gb, b, e, Gb, tab, wo[2], wi[2], m[2] ** 2, 1 - m[2] ** 2, cutoff)
    np.testing.assert_allclose(f1, f2, rtol=1e-12)


@pytest.mark.parametrize("mode", ["Radiance", "Importance"])
@pytest.mark.parametrize("b,e,cutoff", [(0.05, 0.0042, False), (0.05, 0.0042, True), (0.0, 0.0042, True), (1.0, 1.0, False)])
def test_sampled_albedo_is_one_minus_emissivity_including_grazing(mi_spectral, mode, b, e, cutoff):
    """Sampling (Mitsuba's VNDF + cosine mixture) in both modes: the mean weight equals
    1 - eps'(theta) within 4 standard errors (+1e-4 float32), down to cos(theta) = 1e-7 --
    where the non-reciprocal lobe's Importance-mode weights averaged 1.05-1.72."""
    mi = mi_spectral
    shape, bsdf, em = surface(mi, _sr(b, e, cutoff))
    for mu in (1.0, 0.3, 1e-3, 1e-7):
        mean, se = sample_albedo(mi, bsdf, mu, mode, n=400_000, seed=int(mu * 1e7) % 9973)
        expected = 1.0 - emitted_over_planck(mi, em, mu)
        assert abs(mean - expected) <= 4 * se + 1e-4, (mu, mean, se, expected)
        assert mean <= 1.0 + 4 * se + 1e-4


def test_narrow_lobe_equals_builtin_roughconductor(mi_spectral):
    """b = 0: away from grazing the lobe is (1 - eps - rho_d) D G1 G1/(4 mu_i mu_o), the
    separable-Smith GGX of Mitsuba's own roughconductor (perfect mirror Fresnel), because the
    energy-compensating factors q(mu) are 1 where the lobe does not meet the horizon."""
    mi = mi_spectral
    from _kirchhoff import _si

    e, eps = 0.0042, 0.3
    ours = mi.load_dict({"type": "sandford_robertson", "emissivity": eps, "diffuse_reflectivity": 0.0, "b": 0.0,
                         "e": e})
    ref = mi.load_dict({"type": "roughconductor", "material": "none", "distribution": "ggx", "alpha": e,
                        "specular_reflectance": 1.0 - eps})
    rng = np.random.default_rng(6)
    n = 20000
    th = np.arccos(0.5 + 0.5 * rng.random(n))
    wi = np.stack([np.sin(th), np.zeros(n), np.cos(th)])
    wo = np.stack([-wi[0], wi[1], wi[2]]) + rng.normal(scale=2 * e, size=(3, n))
    wo /= np.linalg.norm(wo, axis=0)
    A, B = mi.Vector3f(wi.astype(np.float32)), mi.Vector3f(wo.astype(np.float32))
    ctx = mi.BSDFContext()
    f_ours = np.array(ours.eval(ctx, _si(mi, A, n), B)[0])
    f_ref = np.array(ref.eval(ctx, _si(mi, A, n), B)[0])
    ok = f_ref > 1e-3 * f_ref.max()
    np.testing.assert_allclose(f_ours[ok], f_ref[ok], rtol=3e-4)
    # and where the horizon cuts the lobe the built-in loses energy, ours does not
    mean_ref, _ = sample_albedo(mi, ref, 2e-3, "Radiance", n=200_000)
    mean_ours, se = sample_albedo(mi, ours, 2e-3, "Radiance", n=200_000)
    assert mean_ref < 0.97 * (1 - eps) and mean_ours == pytest.approx(1 - eps, abs=4 * se + 1e-4)


def test_tables_converge_and_reduce_to_thesis_lobe():
    for b, e in BOX:
        T = S.lobe_tables(b, e)
        assert T.residual < 1e-6 and max(T.iterations) < S._SINKHORN_MAX - 1
    # narrow lobe at normal incidence: f_s(mirror) = rho_spec D(0)/(4 H~ cos) (corrected A.10)
    b, e, eps, rho_d = 0.05, 0.0042, 0.11, 0.02
    Gb = S.G(b)
    for th in (0.0, 30.0, 60.0):
        c = math.cos(math.radians(th))
        f_rec = S.reciprocal_specular_brdf(xp, eps, rho_d, b, e, Gb, S.lobe_tables(b, e).packed(False),
                                           np.array(c), np.array(c), 1.0, 0.0, cutoff=False)
        f_th = S.specular_brdf(xp, eps, rho_d, b, e, Gb, c, c, 1.0, 0.0, cutoff=False)
        assert float(f_rec) == pytest.approx(float(f_th), rel=2e-3), th


def test_emitter_refuses_parameters_that_contradict_its_bsdf(mi_spectral):
    mi = mi_spectral
    # (keep the shape alive: an emitter holds a plain pointer to its shape)
    shape, _, em = surface(mi, _sr(0.3, 0.1, True), emitter_extra={"b": 0.1})
    with pytest.raises(ValueError, match="b = 0.1 differs from the shape's sandford_robertson b = 0.3"):
        emitted_over_planck(mi, em, 0.5)
    # agreeing parameters are accepted
    shape2, _, em2 = surface(mi, _sr(0.3, 0.1, True), emitter_extra={"b": 0.3, "emissivity": 0.3 * S.G(0.3)})
    assert 0 < emitted_over_planck(mi, em2, 0.5) < 1
    del shape, shape2


# --- renders: white furnace and isothermal enclosure --------------------------------------
def _sphere_scene(mi, bsdf, env_spectrum, temperature, with_sphere=True, res=48):
    scene = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 3},
        "sensor": {"type": "orthographic",
                   "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0])
                   @ mi.ScalarTransform4f().scale([1.02, 1.02, 1]),
                   "film": {"type": "specfilm", "width": res, "height": res, "rfilter": {"type": "box"},
                            "band": {"type": "regular", "wavelength_min": 9500.0, "wavelength_max": 10500.0,
                                     "values": "1, 1"}},
                   "sampler": {"type": "independent"}},
        "env": {"type": "constant", "radiance": env_spectrum},
    }
    if with_sphere:
        scene["ball"] = {"type": "sphere", "bsdf": bsdf,
                         "emitter": {"type": "thermal", "temperature": temperature,
                                     "wavelength_min": 9500.0, "wavelength_max": 10500.0}}
    return mi.load_dict(scene)


def _ratio_rings(mi, bsdf, env, temperature, n_seeds=4, spp=64, res=48):
    """Per-seed ratio images L/L_env (the environment alone is the reference: B, or 1);
    returns the mean and standard error of the ratio over rings of view angle."""
    # the environment alone: the same expectation in every pixel, so its image mean is the reference
    ref = float(np.array(mi.render(_sphere_scene(mi, bsdf, env, temperature, with_sphere=False, res=res),
                                   spp=256))[..., 0].mean())
    scene = _sphere_scene(mi, bsdf, env, temperature, res=res)
    imgs = np.stack([np.array(mi.render(scene, spp=spp, seed=s))[..., 0] for s in range(n_seeds)]) / ref
    c = (np.arange(res) + 0.5) / res * 2.04 - 1.02
    r = np.hypot(*np.meshgrid(c, c))
    out = []
    for lo, hi in ((0.0, 0.5), (0.5, 0.9), (0.9, 0.985)):  # view angles 0-30, 30-64, 64-80 deg
        sel = (r >= lo) & (r < hi)
        per_seed = imgs[:, sel].mean(axis=1)
        out.append((per_seed.mean(), per_seed.std(ddof=1) / math.sqrt(n_seeds), imgs[:, sel].mean(axis=0)))
    return out


@pytest.mark.isolated  # a render: a crash fails this case alone (conftest.py)
@pytest.mark.parametrize("b,e,cutoff", [(0.0, 0.0042, True), (0.05, 0.0042, True), (0.3, 0.1, True),
                                        (1.0, 1.0, True), (1.0, 1.0, False), (0.5, 3.0, True)])
@pytest.mark.slow
def test_isothermal_enclosure_render(mi_spectral, b, e, cutoff):
    """A 300 K sphere (thermal + sandford_robertson, Kirchhoff pair) in a 300 K blackbody
    environment reads L = B everywhere: every ring of view angle within 3 standard errors
    (+1e-3) of 1.  The non-reciprocal lobe gave rim/centre 1.27/0.90 at e = 1."""
    mi = mi_spectral
    env = {"type": "blackbody", "temperature": 300.0, "wavelength_min": 9000.0, "wavelength_max": 11000.0}
    for mean, se, _pix in _ratio_rings(mi, _sr(b, e, cutoff), env, 300.0):
        assert abs(mean - 1.0) <= 3 * se + 1e-3, (mean, se)


@pytest.mark.slow
@pytest.mark.isolated  # a render: a crash fails this case alone (conftest.py)
@pytest.mark.parametrize("b,e", [(0.05, 0.0042), (1.0, 1.0)])
def test_white_furnace_render(mi_spectral, b, e):
    """eps = 0, no cutoff: the surface reflects everything, L = 1 under a uniform sky of 1."""
    mi = mi_spectral
    d = _sr(b, e, False, eps_frac=0.0, rho_frac=0.4)
    for mean, se, _pix in _ratio_rings(mi, d, {"type": "uniform", "value": 1.0}, 0.0):
        assert abs(mean - 1.0) <= 3 * se + 1e-3, (mean, se)
