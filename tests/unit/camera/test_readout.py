"""The readout of a real array: the ADC's closed form, the fixed pattern's seeding, the ideal limit, the refusals."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mitsuba_ir.camera.model import CameraModel
from mitsuba_ir.camera.readout import Readout, fixed_pattern
from mitsuba_ir.config.readout import PRESETS, ReadoutSpec, parse_temperatures, preset
from mitsuba_ir.config.scenario import DEFAULT
from mitsuba_ir.io.header import RenderHeader

HDR = RenderHeader(oversampling=4.0, image_plane_pixel_m=6.25e-6, range_m=15794.0, bins=2, focal_length_m=6.0,
                   bin_edges_nm=(3400.0, 3800.0, 4200.0), band_lo_m=3.4e-6, band_hi_m=4.2e-6)
SC = dataclasses.replace(DEFAULT, cte=1.0, full_well_e=2e6)


def _camera(**spec) -> CameraModel:
    return CameraModel.for_header(HDR, "insb", 1e-3, SC, readout=ReadoutSpec(**spec))


def _scene(shape=(64, 64)):
    rng = np.random.default_rng(3)
    return rng.uniform(1e3, 5e5, shape)  # photo-electrons, well below the 2e6 well


def test_adc_gain_is_conversion_gain_over_the_lsb():
    ro = Readout(ReadoutSpec(adc_bits=14, conversion_gain_uv_per_e=0.5), 2e6)
    assert ro.full_scale_v == pytest.approx(2e6 * 0.5e-6) and ro.dn_per_e == pytest.approx(2 ** 14 / 2e6, rel=1e-15)
    ro2 = Readout(ReadoutSpec(adc_bits=12, conversion_gain_uv_per_e=2.0, adc_full_scale_v=3.0), 2e6)
    assert ro2.dn_per_e == pytest.approx(2.0e-6 / (3.0 / 4096), rel=1e-15) and ro2.max_dn == 4095


def test_with_every_flaw_off_the_frame_is_the_ideal_frame_digitised():
    """The readout draws the charge exactly as the ideal array does (same seed, same numbers); its DN are
    rint(offset + K e) of that frame."""
    cam = _camera(adc_bits=16, adc_offset_dn=100.0)
    s = _scene()
    nz = cam.noise(s)
    noise = {k: np.asarray(v) * np.ones(s.shape) for k, v in nz.items() if k != "dark_current_e_s"}
    dark = float(nz["dark_current_e_s"]) * cam.integration_time_s
    ideal, _ = cam.frame(s, noise, dark, 7)
    dn, e, sat = cam.digital_frame(s, noise, dark, 7)
    np.testing.assert_array_equal(e, ideal)
    k = cam.digital.dn_per_e
    np.testing.assert_array_equal(dn, np.clip(np.rint(100.0 + k * ideal), 0, 2 ** 16 - 1))
    assert not sat.any() and np.all(dn == np.round(dn))


def test_clipping_defects_and_the_saturation_flag():
    cam = _camera(adc_bits=10, adc_offset_dn=50.0, dead_pixel_rate=0.05, hot_pixel_rate=0.05)
    s = np.full((64, 64), 3e6)  # above the well: charge clipped, top code
    s[:32] = 1e4
    nz = cam.noise(s)
    noise = {k: np.asarray(v) * np.ones(s.shape) for k, v in nz.items() if k != "dark_current_e_s"}
    fp = cam.fixed_pattern(s.shape)
    dn, _, sat = cam.digital_frame(s, noise, 0.0, 1, fp)
    assert dn.min() >= 0 and dn.max() == 1023
    assert np.all(dn[fp.dead] == 50.0) and np.all(dn[fp.hot] == 1023)
    assert np.all(sat[32:][~fp.dead[32:]]) and not sat[:32][~fp.hot[:32]].any()
    assert 0.02 < fp.dead.mean() < 0.08 and 0.02 < fp.hot.mean() < 0.08 and not (fp.dead & fp.hot).any()


def test_stuck_pixels_read_their_own_code_whatever_the_scene_and_leave_the_other_maps():
    """A stuck pixel reads one code of its own at every signal (two frames of different scenes: the same code; the
    codes spread over the ADC's range); adding stuck pixels leaves the dead and hot maps and every spread as they
    were (their codes are drawn after the other maps); the NUC finds every stuck pixel bad; a listed one is stuck."""
    from mitsuba_ir.camera import nuc as N

    base = dict(adc_bits=12, adc_offset_dn=50.0, dead_pixel_rate=0.02, hot_pixel_rate=0.02, prnu_percent=1.0,
                nuc_temperatures_k=(290.0, 330.0))
    cam = _camera(**base, stuck_pixel_rate=0.05)
    fp = cam.fixed_pattern((64, 64))
    fp0 = _camera(**base).fixed_pattern((64, 64))
    assert 0.03 < fp.stuck.mean() < 0.07 and not (fp.stuck & (fp.dead | fp.hot)).any()
    for name in ("gain", "offset_e", "beta", "dead", "hot"):
        np.testing.assert_array_equal(getattr(fp, name), getattr(fp0, name))
    assert not fp0.stuck.any() and fp.defective.sum() == fp0.defective.sum() + fp.stuck.sum()
    frames = []
    for level in (1e4, 1e6):  # two scenes, 100 x apart
        s = np.full((64, 64), level)
        noise = {k: np.asarray(v) * np.ones(s.shape) for k, v in cam.noise(s).items() if k != "dark_current_e_s"}
        frames.append(cam.digital_frame(s, noise, 0.0, 7, fp)[0])
    np.testing.assert_array_equal(frames[0][fp.stuck], frames[1][fp.stuck])
    np.testing.assert_array_equal(frames[0][fp.stuck], fp.stuck_dn[fp.stuck])
    codes = fp.stuck_dn[fp.stuck]
    assert codes.min() >= 0 and codes.max() <= 4095 and np.std(codes) > 0.2 * 4096 / np.sqrt(12) * 4  # spread
    assert np.all(frames[1][~fp.defective] > frames[0][~fp.defective])  # the others respond
    table = N.two_point_nuc(cam, (3.4e-6, 4.2e-6), (64, 64), fp=fp)
    assert table.bad[fp.stuck].all()
    listed = fixed_pattern(ReadoutSpec(adc_bits=12, defects=((3, 4, "stuck"),)), (16, 16))
    assert listed.stuck[3, 4] and int(listed.stuck.sum()) == 1 and not listed.dead[3, 4]


def test_fixed_pattern_is_seeded_and_each_map_independent_of_the_others_spreads():
    a = fixed_pattern(ReadoutSpec(prnu_percent=2.0, dsnu_e=100.0, fpn_seed=4), (128, 128))
    b = fixed_pattern(ReadoutSpec(prnu_percent=2.0, dsnu_e=100.0, fpn_seed=4), (128, 128))
    c = fixed_pattern(ReadoutSpec(prnu_percent=5.0, dsnu_e=100.0, fpn_seed=4), (128, 128))
    d = fixed_pattern(ReadoutSpec(prnu_percent=2.0, dsnu_e=100.0, fpn_seed=5), (128, 128))
    np.testing.assert_array_equal(a.gain, b.gain)
    np.testing.assert_array_equal(a.offset_e, c.offset_e)  # another PRNU leaves the offsets
    np.testing.assert_allclose(c.gain - 1, 2.5 * (a.gain - 1), rtol=0, atol=1e-14)  # the same pattern, scaled
    assert not np.array_equal(a.gain, d.gain)
    # the realised spreads: the spec's within their sampling error (n = 16384: 0.55 % on a standard deviation)
    assert np.std(a.gain) == pytest.approx(0.02, rel=0.03) and np.std(a.offset_e) == pytest.approx(100.0, rel=0.03)
    col = fixed_pattern(ReadoutSpec(column_offset_e=50.0), (64, 64)).offset_e
    assert np.all(np.ptp(col, axis=0) == 0) and np.std(col[0]) > 20  # one offset per column


def test_the_nonlinearity_is_quadratic_in_the_charge():
    ro = Readout(ReadoutSpec(adc_bits=16, nonlinearity_percent=2.0), 1e6)
    fp = fixed_pattern(ro.spec, (4, 4))
    q = np.array([0.0, 2.5e5, 5e5, 1e6])[None, :] * np.ones((4, 1))
    np.testing.assert_allclose(ro.electrons_out(q, fp), q * (1 + 0.02 * q / 1e6), rtol=1e-15)


@pytest.mark.parametrize("bad,match", [
    (dict(adc_bits=0), "adc_bits"), (dict(adc_bits=33), "adc_bits"), (dict(adc_bits=True), "adc_bits"),
    (dict(adc_bits=14, prnu_percent=-1.0), "prnu_percent"), (dict(dsnu_e=float("nan")), "dsnu_e"),
    (dict(dead_pixel_rate=1.5), "dead_pixel_rate"), (dict(conversion_gain_uv_per_e=0.0), "conversion_gain"),
    (dict(adc_bits=14, nuc_temperatures_k=(300.0, 300.0)), "must differ"),
    (dict(nuc_temperatures_k=(290.0, 330.0)), "needs an ADC"), (dict(adc_bits=8, adc_offset_dn=300.0), "offset"),
    (dict(hot_pixel_rate=0.6, dead_pixel_rate=0.6), "at most 1"), (dict(stuck_pixel_rate=-0.1), "stuck_pixel_rate"),
    (dict(stuck_pixel_rate=0.5, dead_pixel_rate=0.6), "at most 1"),
])
def test_bad_readout_values_are_refused_naming_the_field(bad, match):
    with pytest.raises(ValueError, match=match):
        ReadoutSpec(**bad)


def test_nuc_temperatures_parse_and_presets_are_registered():
    assert parse_temperatures("290, 330") == (290.0, 330.0)
    for text in ("290", "a,b", "1,2,3"):
        with pytest.raises(ValueError, match="--nuc"):
            parse_temperatures(text)
    assert preset("IDEAL").readout.ideal and set(PRESETS) >= {"ideal", "mwir_insb_14bit", "lwir_mct_14bit"}
    for p in PRESETS.values():
        assert p.sources and (p.readout.ideal or p.readout.adc_bits == 14)
    with pytest.raises(ValueError, match="choose one of"):
        preset("nope")
    assert math.isclose(ReadoutSpec().with_values(adc_bits=12, prnu_percent=None).adc_bits, 12)
