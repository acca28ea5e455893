"""thermal emitter, temperature textures and banded_sky: unit tests and render tests
against the analytic radiometry."""
import math

import drjit as dr
import numpy as np
import pytest

from mitsuba_ir.physics import radiometry as R
from mitsuba_ir.physics import sandford_robertson as S

Z_EDGES = np.radians([0, 22.5, 67.5, 112.5, 157.5, 180])


def vertical_projected_solid_angles(edges_rad):
    """Projected solid angle seen by a vertical surface of each zenith band: [z - sin z cos z]."""
    F = edges_rad - np.sin(edges_rad) * np.cos(edges_rad)
    return np.diff(F)


def _si(mi, p, n, wi_local, lam_nm=4000.0, uv=(0.5, 0.5)):
    si = dr.zeros(mi.SurfaceInteraction3f, dr.width(p))
    si.p = p
    si.n = n
    si.sh_frame = mi.Frame3f(n)
    si.wi = wi_local
    si.uv = mi.Point2f(*uv)
    si.wavelengths = dr.full(mi.Spectrum, lam_nm, dr.width(p))
    return si


# --- thermal ----------------------------------------------------------------------------
def test_planck_nm_matches_radiometry(mi_spectral):
    mi = mi_spectral
    from mitsuba_ir.kernel.plugins.thermal import planck_nm

    lam = np.array([500.0, 3400.0, 4000.0, 8500.0, 12000.0, 1e5, 4000.0, 4000.0])
    t = np.array([300.0, 300.0, 800.0, 300.0, 3000.0, 1e4, 0.0, 5.0])
    got = np.array(planck_nm(mi.Float(lam), mi.Float(t)))
    ref = R.planck(lam * 1e-9, t) * 1e-9  # W/(m^2 sr nm)
    np.testing.assert_allclose(got, ref, rtol=2e-6, atol=1e-30)  # 500 nm at 300 K: 8e-36 -> 0
    assert got[6] == 0.0 and got[7] == 0.0  # T = 0 and exponent overflow: exact zeros


@pytest.mark.parametrize("b", [0.0, 0.3])
def test_thermal_eval_directional_emissivity(mi_spectral, b):
    mi = mi_spectral
    # without the cutoff the Kirchhoff emissivity is the thesis' eps g(b, theta)/G(b) (A.1)
    em = mi.load_dict({"type": "thermal", "temperature": 650.0, "emissivity": 0.6, "b": b, "cutoff": False})
    th = np.radians([0.0, 30.0, 60.0, 85.0, 90.0])
    wi = mi.Vector3f(np.sin(th), 0 * th, np.cos(th))
    n = len(th)
    si = _si(mi, mi.Point3f(0, 0, 0) + dr.zeros(mi.Point3f, n), mi.Normal3f(0, 0, 1) + dr.zeros(mi.Normal3f, n), wi)
    got = np.array(em.eval(si)[0])
    ref = 0.6 * S.g(S.NP, b, np.cos(th)) / S.G(b) * R.planck(4e-6, 650.0) * 1e-9
    # 2e-5 absolute in emissivity: the float32 tables of the reciprocal lobe
    np.testing.assert_allclose(got[:-1], ref[:-1], rtol=2e-5, atol=2e-5 * float(ref[0]) / 0.6)
    assert got[-1] < 1e-20 * got[0] or b == 0.0  # g(b > 0, 90 deg) = 0


def test_thermal_temperature_gradient(mi_spectral):
    mi = mi_spectral
    em = mi.load_dict({"type": "thermal", "temperature": 500.0})
    params = mi.traverse(em)
    t = params["temperature"]
    dr.enable_grad(t)
    params.update()
    si = _si(mi, mi.Point3f(0, 0, 0), mi.Normal3f(0, 0, 1), mi.Vector3f(0, 0, 1))
    val = em.eval(si)[0]
    dr.backward(val)
    x = R.H * R.C / (4e-6 * R.K_B * 500.0)
    dBdT = R.planck(4e-6, 500.0) * 1e-9 * x / 500.0 * math.exp(x) / math.expm1(x)
    assert float(dr.grad(t)[0]) == pytest.approx(dBdT, rel=1e-4)


# --- textures --------------------------------------------------------------------------
def test_gaussian_hotspot_closed_form_and_one_sided(mi_spectral):
    mi = mi_spectral
    tex = mi.load_dict({"type": "gaussian_hotspot", "peak_temperature": 800.0, "body_temperature": 300.0,
                        "sigma": 0.2, "center": [0.5, 0.0, 0.0], "normal": [1.0, 0.0, 0.0]})
    # points on a vertical cylinder of radius 0.5 about z
    phi = np.array([0.0, 0.2, 0.5, 1.0, 0.0, math.pi])
    z = np.array([0.0, 0.0, 0.1, -0.3, 0.4, 0.0])
    p = mi.Point3f(0.5 * np.cos(phi), 0.5 * np.sin(phi), z)
    nrm = mi.Normal3f(np.cos(phi), np.sin(phi), 0 * phi)
    si = _si(mi, p, nrm, mi.Vector3f(0, 0, 1))
    got = np.array(tex.eval_1(si))
    # distance in the plane normal to n = x-axis: r^2 = y^2 + z^2
    r2 = (0.5 * np.sin(phi)) ** 2 + z**2
    ref = 300.0 + 500.0 * np.exp(-r2 / (2 * 0.2**2))
    ref[-1] = 300.0  # far side is not heated
    np.testing.assert_allclose(got, ref, rtol=1e-6)


def test_gaussian_hotspot_differentiable(mi_spectral):
    mi = mi_spectral
    tex = mi.load_dict({"type": "gaussian_hotspot", "center": [0, 0, 0], "normal": [0, 0, 1]})
    params = mi.traverse(tex)
    pk = params["peak_temperature"]
    dr.enable_grad(pk)
    params.update()
    si = _si(mi, mi.Point3f(0.1, 0.0, 0.0), mi.Normal3f(0, 0, 1), mi.Vector3f(0, 0, 1))
    v = tex.eval_1(si)
    dr.backward(v)
    assert float(dr.grad(pk)[0]) == pytest.approx(math.exp(-0.01 / (2 * 0.04)), rel=1e-6)


def test_temperature_map_bilinear_from_npy(mi_spectral, tmp_path):
    mi = mi_spectral
    arr = np.array([[300.0, 400.0], [500.0, 700.0]], dtype=np.float32)  # rows = v, cols = u
    f = tmp_path / "t.npy"
    np.save(f, arr)
    tex = mi.load_dict({"type": "temperature_map", "filename": str(f)})
    uv = [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.5, 0.5), (0.5, 0.25)]
    vals = []
    for u, v in uv:
        si = _si(mi, mi.Point3f(0, 0, 0), mi.Normal3f(0, 0, 1), mi.Vector3f(0, 0, 1), uv=(u, v))
        vals.append(float(tex.eval_1(si)[0]))
    np.testing.assert_allclose(vals, [300.0, 400.0, 500.0, 475.0, 350.0], rtol=1e-6)
    with pytest.raises(Exception, match="temperatures must be"):
        np.save(f, -arr)
        mi.load_dict({"type": "temperature_map", "filename": str(f)})


# --- banded_sky ------------------------------------------------------------------------
def _sky(mi, values=(1.0, 2.0, 3.0, 4.0, 5.0), **kw):
    return mi.load_dict({"type": "banded_sky", **{f"band_{k}": {"type": "uniform", "value": v}
                                                   for k, v in enumerate(values)}, **kw})


def test_sky_sampling_pdf_exact_and_by_band_power(mi_spectral):
    mi = mi_spectral
    vals = np.array([0.5, 1.0, 8.0, 2.0, 0.0])
    sky = _sky(mi, vals)
    n = 400_000
    rng = np.random.default_rng(0)
    it = dr.zeros(mi.Interaction3f, n)
    it.wavelengths = dr.full(mi.Spectrum, 4000.0, n)
    ds, w = sky.sample_direction(it, mi.Point2f(rng.random(n), rng.random(n)))
    np.testing.assert_allclose(np.array(sky.pdf_direction(it, ds)), np.array(ds.pdf), rtol=1e-6)
    omega = 2 * np.pi * -np.diff(np.cos(Z_EDGES))
    P = omega * vals / np.sum(omega * vals)
    z = np.arccos(np.clip(np.array(ds.d.z), -1, 1))
    frac = np.histogram(z, bins=Z_EDGES)[0] / n
    np.testing.assert_allclose(frac, P, atol=3e-3)
    assert frac[-1] == 0.0  # black band never sampled
    # weight = L / pdf, so E[weight] = integral of L over the sphere
    assert float(dr.mean(w[0])[0]) == pytest.approx(np.sum(omega * vals), rel=1e-5)


def test_sky_eval_by_zenith_and_rotation(mi_spectral):
    mi = mi_spectral
    sky = _sky(mi)
    zen = np.radians([10.0, 40.0, 90.0, 130.0, 170.0])
    d = mi.Vector3f(np.sin(zen), 0 * zen, np.cos(zen))  # towards the sky
    si = dr.zeros(mi.SurfaceInteraction3f, len(zen))
    si.wi = -d
    si.wavelengths = dr.full(mi.Spectrum, 4000.0, len(zen))
    np.testing.assert_allclose(np.array(sky.eval(si)[0]), [1, 2, 3, 4, 5])
    # zenith rotated onto +X
    rot = _sky(mi, to_world=mi.ScalarTransform4f().rotate([0, 1, 0], 90))
    si.wi = -mi.Vector3f(1, 0, 0) + dr.zeros(mi.Vector3f, len(zen))
    assert np.allclose(np.array(rot.eval(si)[0]), 1.0)


def test_sky_interpolated_profiles(mi_spectral):
    mi = mi_spectral
    sky = _sky(mi, (0.0, 4.0, 8.0, 4.0, 0.0), interpolate=True)
    zen = np.radians([0.0, 22.5, 45.0, 67.5, 180.0])
    si = dr.zeros(mi.SurfaceInteraction3f, len(zen))
    si.wi = -mi.Vector3f(np.sin(zen), 0 * zen, np.cos(zen))
    si.wavelengths = dr.full(mi.Spectrum, 4000.0, len(zen))
    np.testing.assert_allclose(np.array(sky.eval(si)[0]), [0.0, 2.0, 4.0, 6.0, 0.0], atol=2e-5)


def test_sky_rejects_bad_edges(mi_spectral):
    mi = mi_spectral
    with pytest.raises(Exception, match="edges must increase"):
        _sky(mi, (1, 2, 3), edges="50, 40")
    with pytest.raises(Exception, match="missing spectrum band_4"):
        _sky(mi, (1, 2, 3, 4))


def test_vertical_band_weights_known_values():
    """Against a direct 2-D quadrature of max(0, n . w) sin(z) over each zenith band and all azimuths,
    n horizontal (a different algorithm from the closed form z - sin z cos z)."""
    from scipy.integrate import dblquad

    ref = [dblquad(lambda phi, z: max(0.0, math.sin(z) * math.cos(phi)) * math.sin(z), a, b,
                   -math.pi / 2, math.pi / 2, epsabs=1e-11)[0] for a, b in zip(Z_EDGES, Z_EDGES[1:])]
    np.testing.assert_allclose(vertical_projected_solid_angles(Z_EDGES), ref, rtol=1e-8)
    np.testing.assert_allclose(ref, [0.0391, 0.7854, 1.4925, 0.7854, 0.0391], atol=5e-5)
    assert vertical_projected_solid_angles(Z_EDGES).sum() == pytest.approx(math.pi, rel=1e-15)


# --- render tests ----------------------------------------------------------------------
def _scene(mi, lo_nm, hi_nm, sky_values=None, T=0.0, eps=0.0, rho_d=1.0, spp=1024, res=3):
    d = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 3},
        "sensor": {"type": "orthographic",
                   "to_world": mi.ScalarTransform4f().look_at(origin=[5, 0, 0], target=[0, 0, 0], up=[0, 0, 1])
                   @ mi.ScalarTransform4f().scale([0.03, 0.03, 1]),
                   "film": {"type": "specfilm", "width": res, "height": res, "rfilter": {"type": "box"},
                            "band": {"type": "irregular", "wavelengths": f"{lo_nm}, {hi_nm}", "values": "1, 1"}},
                   "sampler": {"type": "independent", "sample_count": spp, "seed": 7}},
        "cyl": {"type": "cylinder", "radius": 0.5, "p0": [0, 0, -2], "p1": [0, 0, 2],
                "bsdf": {"type": "sandford_robertson", "emissivity": eps, "diffuse_reflectivity": rho_d,
                         "b": 0.0, "e": 0.0042},
                "emitter": {"type": "thermal", "temperature": T, "emissivity": eps, "b": 0.0}},
    }
    if sky_values is not None:
        d["sky"] = {"type": "banded_sky", **{f"band_{k}": {"type": "uniform", "value": v}
                                             for k, v in enumerate(sky_values)}}
    return mi.load_dict(d)


@pytest.mark.slow
@pytest.mark.isolated  # a render in its own process (conftest.py)
def test_render_cold_lambertian_cylinder_under_banded_sky(mi_spectral):
    """T = 0, b = 0, rho_d = 1: the pixel facing the camera sees (1/pi) sum_k L_k Omega_perp,k."""
    mi = mi_spectral
    vals = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    img = np.array(mi.render(_scene(mi, 3400, 4200, vals, spp=262144)))
    # specfilm with a unit box SRF integrates over the band: divide by its width (800 nm)
    got = img[1, 1, 0] / 800.0
    expected = np.sum(vals * vertical_projected_solid_angles(Z_EDGES)) / math.pi
    assert got == pytest.approx(expected, rel=5e-3)


@pytest.mark.slow
@pytest.mark.isolated  # a render in its own process (conftest.py)
def test_render_uniform_blackbody_cylinder_matches_band_radiance(mi_spectral):
    """eps = 1, b = 0, uniform T: in-band radiance by Gauss-Legendre over narrow bins."""
    mi = mi_spectral
    for (lo, hi), T in (((3400.0, 4200.0), 300.0), ((8500.0, 12000.0), 800.0)):
        x, w = np.polynomial.legendre.leggauss(8)
        lam = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
        w = 0.5 * (hi - lo) * w
        width = 1.0  # nm; narrower bins hit float32 spacing of the bin edges (2.4e-4 nm at 4000 nm)
        total = 0.0
        for li, wi in zip(lam, w):
            img = np.array(mi.render(_scene(mi, li - width / 2, li + width / 2, None, T=T, eps=1.0, rho_d=0.0, spp=256)))
            total += wi * img[1, 1, 0] / width  # W/(m^2 sr nm) x nm
        assert total == pytest.approx(R.band_radiance(T, lo * 1e-9, hi * 1e-9), rel=1e-4)


def test_render_zero_temperature_emits_exactly_zero(mi_spectral):
    mi = mi_spectral
    img = np.array(mi.render(_scene(mi, 3400, 4200, None, T=0.0, eps=1.0, rho_d=0.0, spp=16)))
    assert np.all(img == 0.0)


def test_plugins_load_from_xml(mi_spectral, tmp_path):
    mi = mi_spectral
    xml = """<scene version="3.0.0">
  <emitter type="banded_sky">
    <spectrum name="band_0" value="1"/><spectrum name="band_1" value="2"/><spectrum name="band_2" value="3"/>
    <spectrum name="band_3" value="4"/><spectrum name="band_4" value="5"/>
  </emitter>
  <shape type="sphere">
    <bsdf type="sandford_robertson"><float name="emissivity" value="0.88"/>
      <float name="diffuse_reflectivity" value="0.05"/><float name="b" value="0.08"/><float name="e" value="0.012"/></bsdf>
    <emitter type="thermal"><float name="emissivity" value="0.88"/><float name="b" value="0.08"/>
      <texture type="gaussian_hotspot" name="temperature"><float name="peak_temperature" value="800"/></texture>
    </emitter>
  </shape>
</scene>"""
    scene = mi.load_string(xml)
    names = sorted(type(e).__name__ for e in scene.emitters())
    assert names == ["BandedSky", "ThermalEmitter"]


def test_kirchhoff_consistency_of_thermal_surface(mi_spectral):
    """Emitter's directional emissivity = 1 - (BSDF reflectance) at each angle (no cutoff)."""
    mi = mi_spectral
    from mitsuba_ir.physics.materials import SRMaterial, thermal_surface

    mat = SRMaterial(emissivity=0.4, rho_diff=0.3, b=0.2, e=0.1, cutoff=False)
    bsdf_d, em_d = thermal_surface(mat, 700.0)
    bsdf, em = mi.load_dict(bsdf_d), mi.load_dict(em_d)
    n = 1_000_000
    rng = np.random.default_rng(5)
    for th in (0.0, 45.0, 75.0):
        t = math.radians(th)
        wi = mi.Vector3f(math.sin(t), 0.0, math.cos(t))
        si = _si(mi, mi.Point3f(0, 0, 0), mi.Normal3f(0, 0, 1), wi)
        eps_dir = float(em.eval(si)[0][0]) / (R.planck(4e-6, 700.0) * 1e-9)
        si_n = _si(mi, dr.zeros(mi.Point3f, n), mi.Normal3f(0, 0, 1) + dr.zeros(mi.Normal3f, n),
                   mi.Vector3f(math.sin(t), 0.0, math.cos(t)) + dr.zeros(mi.Vector3f, n))
        _, w = bsdf.sample(mi.BSDFContext(mi.TransportMode.Importance), si_n, mi.Float(rng.random(n)),
                           mi.Point2f(rng.random(n), rng.random(n)))
        assert eps_dir + float(dr.mean(w[0])[0]) == pytest.approx(1.0, abs=4e-3)
    with pytest.raises(ValueError, match="exceeds G"):
        thermal_surface(SRMaterial(emissivity=1.0, rho_diff=0.0, b=0.05), 300.0)


def _vis_scene(mi, emitters, spp, res=8, tilt_deg=0.0):
    """Visible-range scene for light tracing (ptracer cannot write a specfilm).  ``tilt_deg``
    tilts the cylinder axis towards the camera, so the camera sees the surface at that angle
    from its normal."""
    import mitsuba_ir

    t = math.radians(tilt_deg)
    axis = [2 * math.sin(t), 0.0, 2 * math.cos(t)]

    d = {"type": "scene",
         "sensor": {"type": "perspective", "fov": 2.0,
                    "to_world": mi.ScalarTransform4f().look_at(origin=[5, 0, 0], target=[0, 0, 0], up=[0, 0, 1]),
                    "film": {"type": "hdrfilm", "width": res, "height": res, "rfilter": {"type": "box"},
                             "pixel_format": "luminance"},
                    "sampler": {"type": "independent", "sample_count": spp}},
         "cyl": {"type": "cylinder", "radius": 0.5, "p0": [-a for a in axis], "p1": axis,
                 "bsdf": {"type": "diffuse", "reflectance": 1.0}, **emitters.get("shape", {})}}
    d.update(emitters.get("scene", {}))
    return mitsuba_ir.attach_scene(mi.load_dict(d))


def _mean_and_se(img):
    v = np.asarray(img)[..., 0]
    return v.mean(), v.std() / math.sqrt(v.size)


@pytest.mark.slow
@pytest.mark.isolated  # a render in its own process (conftest.py)
def test_light_tracing_sky_matches_path_tracing(mi_spectral):
    """banded_sky.sample_ray: ptracer image of a diffuse cylinder agrees with the path tracer
    (and the built-in constant emitter) within 4 standard errors."""
    mi = mi_spectral
    vals = [1.0, 2.0, 3.0, 4.0, 5.0]
    sky = {"scene": {"sky": {"type": "banded_sky", **{f"band_{k}": {"type": "uniform", "value": v}
                                                       for k, v in enumerate(vals)}}}}
    ref, _ = _mean_and_se(mi.render(_vis_scene(mi, sky, 1024), integrator=mi.load_dict({"type": "path"})))
    lt, se = _mean_and_se(mi.render(_vis_scene(mi, sky, 131072), integrator=mi.load_dict({"type": "ptracer"})))
    assert abs(lt - ref) < 4 * se
    assert se / ref < 0.03  # the check has teeth


@pytest.mark.slow
@pytest.mark.isolated  # a render in its own process (conftest.py)
@pytest.mark.parametrize("b", [0.0, 0.9])
def test_light_tracing_thermal_matches_path_tracing(mi_spectral, b):
    """thermal.sample_ray / sample_wavelengths: a 5000 K cylinder, visible band, seen at 60 deg
    from its normal; with b = 0.9 the emission there is g = 0.29 of its normal value, so a
    light-tracing path that ignored the direction would be off by a factor 3."""
    mi = mi_spectral
    em = {"shape": {"emitter": {"type": "thermal", "temperature": 5000.0, "emissivity": S.G(b), "b": b,
                                "wavelength_min": 360.0, "wavelength_max": 830.0},
                    "bsdf": {"type": "sandford_robertson", "emissivity": S.G(b), "diffuse_reflectivity": 0.0,
                             "b": b}}}
    ref, _ = _mean_and_se(mi.render(_vis_scene(mi, em, 256, tilt_deg=60), integrator=mi.load_dict({"type": "path"})))
    lt, se = _mean_and_se(mi.render(_vis_scene(mi, em, 131072, tilt_deg=60),
                                    integrator=mi.load_dict({"type": "ptracer"})))
    assert abs(lt - ref) < 4 * se
    assert se / ref < 0.03


@pytest.mark.parametrize("interpolate", [True, False])
def test_packed_sky_equals_its_band_spectra(mi_spectral, interpolate):
    """banded_sky with ``irregular`` bands on common wavelength nodes evaluates them from one packed table (one
    interval search for all bands): equal to Mitsuba's own ``irregular`` evaluation of each band (the unpacked
    path), within float32 rounding, at random directions and wavelengths, at the profile zeniths, at the nodes and
    outside them (zero); bands on different nodes are not packed."""
    mi = mi_spectral
    rng = np.random.default_rng(11)
    nodes = np.sort(rng.uniform(3300.0, 4300.0, 31))
    bands = {f"band_{k}": {"type": "irregular", "wavelengths": ", ".join(f"{x:.6f}" for x in nodes),
                           "values": ", ".join(f"{v:.6e}" for v in rng.uniform(1e-8, 1e-5, 31))} for k in range(6)}
    kw = {"interpolate": True, "profile_zenith": "0, 28.4, 45, 90, 135, 180"} if interpolate else {}
    sky = mi.load_dict({"type": "banded_sky", "edges": "14.2, 36.7, 67.5, 112.5, 157.5", **bands, **kw})
    assert sky.m_packed is not None
    n = 100_000
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    z_special = np.radians([0.0, 14.2, 28.4, 36.7, 45.0, 67.5, 90.0, 112.5, 135.0, 157.5, 180.0])
    d[:len(z_special)] = np.stack([np.sin(z_special), 0 * z_special, np.cos(z_special)], axis=1)
    lam = rng.uniform(3200.0, 4400.0, size=(n, 4))
    lam[:8] = np.resize(nodes[[0, 1, 15, 30]], (8, 4))  # exactly on nodes, the last one included
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wi = mi.Vector3f(*(mi.Float(np.ascontiguousarray(-d[:, j], np.float32)) for j in range(3)))
    si.wavelengths = mi.Spectrum(*[mi.Float(np.ascontiguousarray(lam[:, j], np.float32)) for j in range(4)])
    packed = np.array(sky.eval(si))
    table, sky.m_packed = sky.m_packed, None
    reference = np.array(sky.eval(si))  # each band through Mitsuba's irregular spectrum
    sky.m_packed = table
    outside = (lam.T < nodes[0]) | (lam.T > nodes[-1])
    assert outside.sum() > 1000 and np.all(packed[outside] == 0) and np.all(reference[outside] == 0)
    np.testing.assert_allclose(packed, reference, rtol=3e-6, atol=0)
    other = dict(bands, band_5={**bands["band_5"], "wavelengths": ", ".join(f"{x + 1:.6f}" for x in nodes)})
    assert mi.load_dict({"type": "banded_sky", "edges": "14.2, 36.7, 67.5, 112.5, 157.5", **other}).m_packed is None
