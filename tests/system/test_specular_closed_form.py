"""The specular layer in closed form (mitsuba_ir.render.specular): its lobe table against an independent quadrature of
the BSDF over the sphere and against the BSDF's own reflectance, its interpolation error bounded, its per-hit lookup
equal to the NumPy reference, and the layer against the rendered pass within the pass's Monte Carlo error -- on
the bright parts and on the dark ones, where the lobe's far tail carries the bright horizon."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mitsuba_ir.kernel import lobe_quadrature as LQ
from mitsuba_ir.kernel.hostmem import host_array
from mitsuba_ir.render import specular as S
from mitsuba_ir.render.core import render_scene

SCENES = Path(__file__).resolve().parents[2] / "mitsuba_ir" / "scene" / "shipped"
PZ = [0.0, 28.4, 45.0, 90.0, 135.0, 180.0]  # the shipped skies' profile angles


def _scene(mi, band="mwir", **defines):
    return mi.load_file(str(SCENES / f"detec_{band}.xml"), parallel=False, **{k: str(v) for k, v in defines.items()})


def _sphere_reference(mi, bsdf, wo, zen, n=1500):
    """W_j by BSDF.eval on a (zenith, azimuth) grid about the world zenith: midpoints in zenith angle and azimuth,
    exact solid angles -- right wherever h_j is far from the lobe's peak (the grid does not resolve the peak)."""
    import drjit as dr

    a = np.array([1.0, 0.0, 0.0]) if abs(zen[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, zen)
    x /= np.linalg.norm(x)
    y = np.cross(zen, x)
    zg = np.radians(np.linspace(0.0, 180.0, n + 1))
    zc, ph = 0.5 * (zg[1:] + zg[:-1]), (np.arange(n) + 0.5) / n * 2 * math.pi
    Z, P = np.meshgrid(zc, ph, indexing="ij")
    d = ((np.sin(Z) * np.cos(P))[..., None] * x + (np.sin(Z) * np.sin(P))[..., None] * y
         + np.cos(Z)[..., None] * zen).reshape(-1, 3)
    si = dr.zeros(mi.SurfaceInteraction3f, len(d))
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.wi = mi.Vector3f(*(mi.Float(host_array(np.full(len(d), c))) for c in wo))
    si.wavelengths = mi.Spectrum(3800.0)
    ctx = mi.BSDFContext()
    ctx.type_mask = +(mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.DeltaReflection)
    f = np.asarray(bsdf.eval(ctx, si, mi.Vector3f(*(mi.Float(host_array(c)) for c in d.T))), float)[0]
    dom = (np.cos(zg[:-1]) - np.cos(zg[1:]))[:, None] * np.full(n, 2 * math.pi / n)[None]
    zd = np.degrees(Z).ravel()
    out = []
    for j in range(len(PZ)):
        lo = (zd - PZ[j - 1]) / (PZ[j] - PZ[j - 1]) if j > 0 else np.ones_like(zd)
        hi = (PZ[j + 1] - zd) / (PZ[j + 1] - PZ[j]) if j < len(PZ) - 1 else np.ones_like(zd)
        out.append(float(np.sum(f * np.clip(np.minimum(lo, hi), 0, 1) * dom.ravel())))
    return np.array(out)


def test_hit_coordinates_invert_the_node_frames():
    rng = np.random.default_rng(0)
    z, mu, psi = rng.uniform(0, 180, 500), rng.uniform(0, 1, 500), rng.uniform(0, 180, 500)
    wo, zen = S.node_frames(z, mu, psi)
    np.testing.assert_allclose(np.linalg.norm(zen, axis=1), 1.0, atol=1e-12)
    z2, mu2, psi2 = S.hit_coordinates(wo, zen)
    np.testing.assert_allclose(np.c_[z2, mu2, psi2], np.c_[z, mu, psi], atol=1e-8)
    # the same geometry turned about the normal and about the world zenith gives the same coordinates
    c, s = math.cos(0.7), math.sin(0.7)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    np.testing.assert_allclose(np.array(S.hit_coordinates(wo @ rot.T, zen @ rot.T)), np.array([z, mu, psi]), atol=1e-8)


@pytest.mark.slow
def test_the_lobe_weights_match_an_independent_sphere_quadrature_and_the_bsdfs_reflectance(mi_spectral):
    """The far tail (hats at least 5 deg from the mirror zenith: the horizon seen in a lobe aimed at the dark zenith)
    within 8 % of BSDF.eval summed over a 1500^2 sphere grid at five geometries; the sum over the hats is the BSDF's
    specular reflectance 1 - eps(theta) - rho_d g / G from its own directional emissivity (b = 0 and b = 0.3)."""
    mi = mi_spectral
    import drjit as dr

    nodes = [(28.0, 0.5, 60.0), (28.0, 0.9, 0.0), (10.0, 0.3, 120.0), (60.0, 0.1, 90.0), (150.0, 0.7, 30.0)]
    z, mu, psi = (np.array(v) for v in zip(*nodes))
    wo, zen = S.node_frames(z, mu, psi)
    bsdf = _scene(mi).shapes()[0].bsdf()
    W = LQ.lobe_weights(bsdf, wo, zen, PZ, 3800.0, S.QUAD_POINTS, S.TAIL_POINTS)
    for i, zm in enumerate(z):
        ref = _sphere_reference(mi, bsdf, wo[i], zen[i])
        far = [j for j in range(len(PZ)) if min(abs(zm - PZ[max(j - 1, 0)]), abs(zm - PZ[min(j + 1, len(PZ) - 1)]))
               > 5.0 and not PZ[max(j - 1, 0)] <= zm <= PZ[min(j + 1, len(PZ) - 1)]]
        assert far and ref[far].sum() > 1e-6
        err = np.abs(W[i, far] - ref[far]).sum() / ref[far].sum()
        assert err < 0.08, (nodes[i], W[i, far], ref[far])
    for b in (0.0, 0.3):
        bsdf = _scene(mi, b=b).shapes()[0].bsdf()
        W = LQ.lobe_weights(bsdf, wo, zen, PZ, 3800.0, S.QUAD_POINTS, S.TAIL_POINTS)
        si = dr.zeros(mi.SurfaceInteraction3f, len(mu))
        si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
        si.wi = mi.Vector3f(*(mi.Float(host_array(c)) for c in wo.T))
        si.wavelengths = mi.Spectrum(3800.0)
        spec = 1.0 - np.asarray(bsdf.directional_emissivity(si), float)[0] \
            - np.asarray(bsdf.eval_diffuse_reflectance(si), float)[0]
        np.testing.assert_allclose(W.sum(axis=1), spec, rtol=2e-3)


@pytest.mark.slow
def test_the_table_is_cached_and_its_interpolation_error_bounded(mi_spectral, tmp_path, monkeypatch):
    """2000 random geometries (mu = u^2: half of them within 14 deg of grazing): the table's trilinear value within
    2e-3 (max, summed over the hats) and 4e-4 (RMS) of the direct quadrature for a reflectance of 0.2; the table is
    kept on disk and read back equal; another lobe width is another entry; the Dr.Jit lookup of the hits equals the
    NumPy one."""
    monkeypatch.setenv("MITSUBA_IR_CACHE", str(tmp_path))
    mi = mi_spectral
    bsdf = _scene(mi).shapes()[0].bsdf()
    err = S.table_error(bsdf, PZ, 3800.0)
    assert err["scale"] == pytest.approx(0.2, rel=5e-3)
    assert err["max"] < 2e-3 and err["rms"] < 4e-4, err
    files = list((tmp_path / S.CACHE_NAME).glob("*.npz"))
    assert len(files) == 1
    again = S.lobe_table(bsdf, PZ, 3800.0)
    np.testing.assert_array_equal(again.values, np.load(files[0])["values"])
    S.lobe_table(_scene(mi, e=0.01).shapes()[0].bsdf(), PZ, 3800.0)
    assert len(list((tmp_path / S.CACHE_NAME).glob("*.npz"))) == 2

    from mitsuba_ir.kernel.inspect import trace_crop

    scene = _scene(mi, film_size=256)
    tr = trace_crop(mi, scene, scene.sensors()[0], (100, 40, 60, 140), 256, 4)
    a = LQ.hit_weights(tr.si, tr.hit, (again.z_deg, again.mu, again.psi_deg), again.values)
    z, mu, psi = S.hit_coordinates(*S.hit_geometry(tr.si, tr.hit))
    assert len(a) > 10000
    np.testing.assert_allclose(a, again(z, mu, psi) * (mu > 0)[:, None], atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("band", ["mwir", "lwir"])
def test_closed_form_specular_layer_equals_the_rendered_one(band, mi_spectral):
    """Two independent 64-spp renders of the specular pass and the closed form (256^2, 2 bins): the layer's mean over
    the covered pixels and over the darker half of them (where the lobe's far tail carries the horizon: 11 % low
    without the tail's quadrature) within 4 standard errors; per pixel the closed form's squared bias at most half
    the pass's variance (E[(c - a)(c - b)] = bias^2); the other layers unchanged; the header says how it was made."""
    ov = {"film_size": 256}
    kw = dict(spp=64, bins=2, closed_form_diffuse=True)
    a, b = (render_scene(SCENES / f"detec_{band}.xml", None, ov, seed=s, **kw) for s in (3, 11))
    c = render_scene(SCENES / f"detec_{band}.xml", None, ov, seed=3, closed_form_specular=True, **kw)
    assert "specular (closed form)" in c.passes
    assert c.image.attrs["mitsubaIR.specularLayer"].startswith("closed form")
    assert a.image.attrs["mitsubaIR.specularLayer"] == "rendered"
    cov = a.image.extra["A"] > 0
    la, lb, lc = (r.image.layers["specular"][:, cov].astype(float) for r in (a, b, c))
    var = 0.5 * np.mean((la - lb) ** 2, axis=1)
    assert np.all(np.mean((lc - la) * (lc - lb), axis=1) < 0.5 * var)
    for k in range(la.shape[0]):
        dark = la[k] < np.median(la[k])
        for sel in (np.ones_like(dark), dark):
            d = lc[k, sel] - la[k, sel]
            se = d.std() / math.sqrt(sel.sum())
            assert abs(d.mean()) < 4 * se, (band, k, d.mean() / la[k, sel].mean(), se / la[k, sel].mean())
    np.testing.assert_array_equal(c.image.layers["emission"], a.image.layers["emission"])
    np.testing.assert_array_equal(c.image.layers["diffuse"], a.image.layers["diffuse"])


@pytest.mark.parametrize("defines, why", [({"e": 1e-5}, "mirror"), ({}, None)])
def test_where_the_closed_form_does_not_hold_the_pass_is_rendered_and_the_header_says_why(defines, why, mi_spectral):
    mi = mi_spectral
    scene = _scene(mi, **defines)
    got = S.applicable(mi, scene)
    assert (got is None) if why is None else (why in got)
    flat = mi.load_string((SCENES / "detec_mwir.xml").read_text().replace(
        '<boolean name="interpolate" value="true" />', '<boolean name="interpolate" value="false" />')
        .replace('value="data/missile.ply"', f'value="{SCENES / "data" / "missile.ply"}"'), parallel=False)
    assert "interpolate" in S.applicable(mi, flat)
    if why is not None:
        r = render_scene(SCENES / "detec_mwir.xml", None, {"film_size": 64, **defines}, spp=1, bins=1,
                         closed_form_specular=True)
        assert "specular" in r.passes and why in r.image.attrs["mitsubaIR.specularLayer"]
