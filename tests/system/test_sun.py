"""The sun in the scene: a directional emitter reflected by the Sandford-Robertson BSDF in the render's ``solar``
pass, against closed forms (a Lambertian plate: rho E cos(theta)/pi; a shadow; the glint of a sphere where the
mirror direction says), and the scene generator placing LOWTRAN's sun."""
import math

import numpy as np
import pytest

from mitsuba_ir.io import lowtran7
from mitsuba_ir.physics import atmosphere as am
from mitsuba_ir.physics.bins import Bins
from mitsuba_ir.render.core import render_scene

LO_NM, HI_NM = 3400.0, 4200.0
#: a made-up solar irradiance spectrum [W/(m^2 nm)] with structure inside the band (linear interpolation)
SUN_NM = np.array([3300.0, 3600.0, 3800.0, 3900.0, 4300.0])
SUN_E = np.array([0.012, 0.010, 0.004, 0.009, 0.006])


def _clear_atmosphere():
    """tau = 1, no path radiance, black sky: what the solar layer holds is the reflected sun alone."""
    lam = np.linspace(3.0e-6, 4.6e-6, 33)
    z = np.zeros_like(lam)
    return am.Atmosphere(lam, np.ones_like(lam), z, z, (0.0, 180.0), np.zeros((2, len(lam))), source="clear test")


def _scene(tmp_path, shapes: str, sun_dir, hotspot=(0.0, 0.0, 0.0), film=32) -> str:
    """An orthographic camera looking straight down at the origin over a 2 m field, the sun towards ``sun_dir``, a
    black sky (a scene's emitter sampling needs one emitter of non-zero sampling weight)."""
    d = -np.asarray(sun_dir, float) / np.linalg.norm(sun_dir)
    xml = f"""<scene version="3.0.0">
  <default name="spp" value="4"/><default name="film_size" value="{film}"/><default name="fpa_pixels" value="{film}"/>
  <default name="band_lo_nm" value="{LO_NM}"/><default name="band_hi_nm" value="{HI_NM}"/>
  <default name="range_m" value="1000"/><default name="focal_length_m" value="1"/>
  <default name="pixel_pitch_m" value="0.001"/><default name="max_depth" value="2"/>
  <default name="hotspot_center" value="{','.join(f'{v:.9g}' for v in hotspot)}"/>
  <sensor type="orthographic"><transform name="to_world"><scale x="1" y="1"/>
    <lookat origin="0,0,10" target="0,0,0" up="0,1,0"/></transform>
    <film type="specfilm"><integer name="width" value="$film_size"/><integer name="height" value="$film_size"/>
      <spectrum type="regular" name="band"><float name="wavelength_min" value="$band_lo_nm"/>
      <float name="wavelength_max" value="$band_hi_nm"/><string name="values" value="1, 1"/></spectrum></film>
  </sensor>
  <emitter type="directional" id="sun"><vector name="direction" value="{','.join(f'{v:.9g}' for v in d)}"/>
    <float name="sampling_weight" value="0"/>
    <spectrum type="irregular" name="irradiance"><string name="wavelengths" value="{','.join(map(str, SUN_NM))}"/>
    <string name="values" value="{','.join(map(str, SUN_E))}"/></spectrum></emitter>
  <emitter type="constant"><spectrum name="radiance" value="0"/></emitter>
  {shapes}
</scene>"""
    p = tmp_path / "sun.xml"
    p.write_text(xml)
    return p


def _sr(rho_s, rho_d, e=0.05):
    return (f'<bsdf type="sandford_robertson"><float name="specular_reflectivity" value="{rho_s}"/>'
            f'<float name="diffuse_reflectivity" value="{rho_d}"/><float name="b" value="0"/>'
            f'<float name="e" value="{e}"/></bsdf>')


def _band_mean_e(k_bins):
    B = Bins(LO_NM * 1e-9, HI_NM * 1e-9, k_bins)
    return B.mean(lambda lam: np.interp(lam * 1e9, SUN_NM, SUN_E))


def _within_mc(cube, expect):
    """Each bin's pixels (K, h, w) average to ``expect`` (K,) within 4 standard errors, with < 10 % scatter."""
    for k, e in enumerate(np.atleast_1d(expect)):
        v = np.asarray(cube[k], float).ravel()
        se = v.std(ddof=1) / np.sqrt(v.size)
        assert abs(v.mean() - e) < 4 * se + 1e-7 * e and v.std() < 0.1 * e, (k, v.mean(), e, se)


@pytest.mark.slow
def test_sun_on_a_lambertian_plate_is_rho_e_cos_over_pi_and_shadows_are_dark(tmp_path, mi_spectral):
    """A horizontal Lambertian plate (SR with rho_spec 0, b 0) under the sun 35 deg from the zenith: every fully
    covered pixel of the solar layer equals rho_d E_k cos(35 deg) / pi per bin within Monte Carlo error (the pass
    samples no directions, but each sample's wavelengths are random: 4 sigma of the pixels' scatter, which is
    < 10 %); a second plate above one half shadows it (0 there); the header records the sun's
    band-mean irradiance and its direction."""
    zen = math.radians(35.0)
    sun = (math.sin(zen), 0.0, math.cos(zen))
    plate = f'<shape type="rectangle"><transform name="to_world"><scale x="2" y="2"/></transform>{_sr(0.0, 0.4)}</shape>'
    r = render_scene(_scene(tmp_path, plate, sun), None, None, bins=4, atmosphere=_clear_atmosphere())
    assert "solar" in r.passes
    sol = r.image.layers["solar"]
    expect = 0.4 * _band_mean_e(4) * math.cos(zen) / math.pi
    _within_mc(sol, expect)  # the plate fills the field
    np.testing.assert_allclose(r.image.header.solar_irradiance, _band_mean_e(4), rtol=1e-6)
    assert "zenith 35.000 deg" in r.image.header.sun
    # a shade 1 m above x = 1..3 m: the sun (towards +x) casts its shadow at x = 1 - tan(35 deg) = 0.30 m and beyond
    shade = ('<shape type="rectangle"><transform name="to_world"><scale x="1" y="4"/><translate x="2" z="1"/>'
             f'</transform>{_sr(0.0, 0.0)}</shape>')
    r2 = render_scene(_scene(tmp_path, plate + shade, sun), None, None, bins=1, atmosphere=_clear_atmosphere())
    s2 = r2.image.layers["solar"][0]
    x = (np.arange(32) + 0.5) / 32 * 2 - 1  # film columns -> world x at the plate (the camera's +x is world -x or +x)
    _within_mc(s2[:, np.abs(x) < 0.25][None], 0.4 * _band_mean_e(1) * math.cos(zen) / math.pi)
    sides = s2[:, x > 0.35], s2[:, x < -0.35]
    assert sorted(int(np.count_nonzero(a)) for a in sides)[0] == 0  # one side in the shadow, all dark
    assert max(int(np.count_nonzero(a)) for a in sides) == sides[0].size  # the other lit
    # the sun below the plate's horizon (behind it): nothing
    r3 = render_scene(_scene(tmp_path, plate, (0.3, 0.0, -1.0)), None, None, bins=1, atmosphere=_clear_atmosphere())
    assert not np.any(r3.image.layers["solar"])


@pytest.mark.slow
def test_the_glint_of_a_sphere_is_where_the_mirror_direction_says(tmp_path, mi_spectral):
    """A glossy SR sphere (rho_spec 0.9, lobe e = 0.05) seen from above, the sun 40 deg from the zenith: the
    brightest pixel of the solar layer is the image of the point whose normal bisects the view and sun
    directions, n = (v + s)/|v + s|, within one pixel (the header's film position of that point)."""
    zen = math.radians(40.0)
    s = np.array([0.0, math.sin(zen), math.cos(zen)])
    v = np.array([0.0, 0.0, 1.0])
    n = (s + v) / np.linalg.norm(s + v)
    sphere = f'<shape type="sphere"><float name="radius" value="0.8"/>{_sr(0.9, 0.0)}</shape>'
    r = render_scene(_scene(tmp_path, sphere, s, hotspot=tuple(0.8 * n), film=64), None, None, bins=1,
                     atmosphere=_clear_atmosphere())
    img = r.image.layers["solar"][0]
    iy, ix = np.unravel_index(np.argmax(img), img.shape)
    fx, fy = r.image.header.hotspot_film_px
    assert math.hypot(ix + 0.5 - fx, iy + 0.5 - fy) <= 1.0, ((ix, iy), (fx, fy))
    assert math.hypot(fx - 32, fy - 32) > 8  # the glint is off centre: the test can tell a wrong mirror direction
    # mirrored sun -> mirrored glint (the sign of the direction is honoured)
    r2 = render_scene(_scene(tmp_path, sphere, s * [1, -1, 1], hotspot=tuple(0.8 * n * [1, -1, 1]), film=64), None,
                      None, bins=1, atmosphere=_clear_atmosphere())
    img2 = r2.image.layers["solar"][0]
    iy2, ix2 = np.unravel_index(np.argmax(img2), img2.shape)
    fx2, fy2 = r2.image.header.hotspot_film_px
    assert math.hypot(ix2 + 0.5 - fx2, iy2 + 0.5 - fy2) <= 1.0 and math.hypot(fx2 - fx, fy2 - fy) > 16


def test_the_scene_generator_places_lowtrans_sun_in_the_scene_frame():
    """The scene's +Y is the line of sight's horizontal direction (azimuth 40 deg in the thesis), +X 90 deg
    clockwise from it, +Z up: the sun due east at 30 deg elevation is at (cos 30 cos 50, -cos 30 sin 50 ...)."""
    from mitsuba_ir.physics.sun import SunPosition
    from mitsuba_ir.scene.builder import sun_direction

    d = sun_direction(SunPosition(60.0, 90.0), 40.0)  # east, 30 deg up; the line of sight points 40 deg east of N
    # east is 50 deg clockwise from the line of sight: +Y component cos 50, +X component sin 50 (times cos 30)
    np.testing.assert_allclose(d, [math.cos(math.radians(30)) * math.sin(math.radians(50)),
                                   math.cos(math.radians(30)) * math.cos(math.radians(50)), 0.5], atol=1e-12)
    np.testing.assert_allclose(sun_direction(SunPosition(0.0, 123.0), 40.0), [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(sun_direction(SunPosition(90.0, 40.0), 40.0), [0, 1, 0], atol=1e-12)


@pytest.mark.slow
@pytest.mark.skipif(not __import__("mitsuba_ir.io.lowtran7", fromlist=["available"]).available()[0],
                    reason="LOWTRAN7 is not built here")
def test_a_generated_engagement_scene_carries_lowtrans_sun_and_atmosphere(tmp_path, mi_spectral):
    """The thesis' engagement at its stated noon, generated with for_engagement's atmosphere: the scene's tables
    are that atmosphere's (the render's path radiances are its band means, 1e-6), its sun emitter points along
    sun_direction with LOWTRAN's direct irradiance, and the render's solar layer lights the side wall; at night
    the generator writes no sun and the render has no solar pass."""
    import xml.etree.ElementTree as ET

    from mitsuba_ir.physics import sun as S
    from mitsuba_ir.scene.builder import DetecConfig, sun_direction, write_scene_files

    noon = S.thesis_noon()
    atm = lowtran7.engagement(sun=noon)
    write_scene_files(tmp_path, DetecConfig(atmosphere=atm, oversampling=1, spp=2))
    root = ET.parse(tmp_path / "detec_mwir.xml").getroot()
    em = next(e for e in root.iter("emitter") if e.get("type") == "directional")
    d = [float(x) for x in em.find("vector").get("value").split(",")]
    np.testing.assert_allclose(d, -sun_direction(noon, 40.0), atol=1e-8)
    r = render_scene(tmp_path / "detec_mwir.xml", None, None, bins=2)
    h = r.image.header
    B = Bins(3.4e-6, 4.2e-6, 2)
    np.testing.assert_allclose(h.path_radiance_target, B.mean(lambda l: am.per_nm(atm.path_radiance(l))), rtol=1e-6)
    np.testing.assert_allclose(h.solar_irradiance, B.mean(lambda l: am.per_nm(atm.solar_irradiance_at(l))),
                               rtol=1e-6)
    assert "solar" in r.passes and r.image.layers["solar"].max() > 0 and "lowtran7" in h.atmosphere
    night = lowtran7.engagement(sun=S.position("2007-07-14T02:00:00-07:00", *S.THESIS_SITE))
    write_scene_files(tmp_path / "night", DetecConfig(atmosphere=night, oversampling=1, spp=2))
    assert 'type="directional"' not in (tmp_path / "night" / "detec_mwir.xml").read_text()
