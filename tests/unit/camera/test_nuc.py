"""The two-point NUC: exact for a linear array, a residual with its zeros at T1 and T2 (closed form) where the
non-linearity varies from pixel to pixel, the bad pixels found and replaced."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mitsuba_ir.camera import nuc as N
from mitsuba_ir.camera.model import CameraModel
from mitsuba_ir.config.readout import ReadoutSpec
from mitsuba_ir.config.scenario import DEFAULT
from mitsuba_ir.io.header import RenderHeader

HDR = RenderHeader(oversampling=4.0, image_plane_pixel_m=6.25e-6, range_m=15794.0, bins=2, focal_length_m=6.0,
                   bin_edges_nm=(3400.0, 3800.0, 4200.0), band_lo_m=3.4e-6, band_hi_m=4.2e-6)
SC = dataclasses.replace(DEFAULT, cte=1.0, full_well_e=5e6)
BAND, SHAPE = (3.4e-6, 4.2e-6), (64, 64)


def _camera(**spec) -> CameraModel:
    base = dict(adc_bits=16, adc_offset_dn=3000.0, nuc_temperatures_k=(290.0, 500.0))
    return CameraModel.for_header(HDR, "insb", 1e-3, SC, readout=ReadoutSpec(**{**base, **spec}))


def test_flat_field_signal_scales_with_integration_time_and_follows_planck():
    cam = _camera()
    s = N.flat_field_signal_e(cam, BAND, 300.0)
    assert N.flat_field_signal_e(cam.with_integration_time(2e-3), BAND, 300.0) == pytest.approx(2 * s, rel=1e-12)
    # the in-band photon radiance ratio at 300 K / 400 K sets the ratio (QE and optics vary slowly over the band)
    from mitsuba_ir.physics.radiometry import band_radiance

    r = band_radiance(400.0, *BAND, photon=True) / band_radiance(300.0, *BAND, photon=True)
    assert N.flat_field_signal_e(cam, BAND, 400.0) / s == pytest.approx(r, rel=0.05)


def test_a_linear_array_is_corrected_exactly_at_every_temperature():
    cam = _camera(prnu_percent=3.0, dsnu_e=2e4, column_offset_e=1e4)
    table = N.two_point_nuc(cam, BAND, SHAPE, noise_free=True)
    r = N.residual_nonuniformity(cam, BAND, table, [260.0, 290.0, 380.0, 500.0, 520.0], SHAPE)
    assert max(r["residual_dn"]) < 1e-8 and min(r["raw_dn"]) > 5.0


def test_the_residual_of_a_nonlinearity_spread_is_the_closed_form_with_zeros_at_t1_and_t2():
    """C_i(q) = <y1> + (<y2> - <y1>) (q - q1) / (q2 - q1) (1 + b_i (q + q1) / F) / (1 + b_i (q1 + q2) / F), exact
    for y_i = a + K (q + b_i q^2 / F + o_i) (q the collected charge, F the full well)."""
    cam = _camera(nonlinearity_percent=1.0, nonlinearity_spread_percent=0.5, dsnu_e=1e4)
    fp = cam.fixed_pattern(SHAPE)
    table = N.two_point_nuc(cam, BAND, SHAPE, fp=fp, noise_free=True)
    dark = float(cam.noise(np.zeros((1, 1)))["dark_current_e_s"]) * cam.integration_time_s
    q1, q2 = (N.flat_field_signal_e(cam, BAND, t) + dark for t in (290.0, 500.0))
    y1, y2 = table.level1_dn.mean(), table.level2_dn.mean()
    F = SC.full_well_e
    for T in (250.0, 290.0, 400.0, 500.0):
        q = N.flat_field_signal_e(cam, BAND, T) + dark
        c = table.gain * N.flat_level_dn(cam, BAND, T, SHAPE, fp) + table.offset_dn
        closed = y1 + (y2 - y1) * (q - q1) / (q2 - q1) * (1 + fp.beta * (q + q1) / F) / (1 + fp.beta * (q1 + q2) / F)
        np.testing.assert_allclose(c, closed, rtol=1e-10)
    r = N.residual_nonuniformity(cam, BAND, table, [250.0, 290.0, 400.0, 500.0], SHAPE)
    assert r["residual_dn"][1] < 1e-7 and r["residual_dn"][3] < 1e-7  # zero at T1 and T2
    assert r["residual_dn"][0] > 1e-3 and r["residual_dn"][2] > 1e-2  # not elsewhere


def test_a_noisy_calibration_leaves_its_averaged_temporal_noise():
    """Calibrated on n averaged frames, the residual at T1 is the temporal noise / sqrt(n) (x sqrt(2): both views
    enter the gain; at T1 the offset's view dominates, measured within 20 %)."""
    cam = _camera(prnu_percent=2.0)
    n = 8
    table = N.two_point_nuc(cam, BAND, SHAPE, seed=3, n_frames=n)
    s1 = N.flat_field_signal_e(cam, BAND, 290.0)
    sigma_dn = float(np.asarray(cam.noise(np.array([s1]))["total"]).ravel()[0]) * cam.digital.dn_per_e
    r = N.residual_nonuniformity(cam, BAND, table, [290.0], SHAPE)
    assert r["residual_dn"][0] == pytest.approx(np.sqrt(sigma_dn ** 2 + 1 / 12) / np.sqrt(n), rel=0.2)


def test_dead_and_hot_pixels_are_found_and_replaced_by_their_neighbours():
    cam = _camera(prnu_percent=3.0, dead_pixel_rate=0.01, hot_pixel_rate=0.005)
    fp = cam.fixed_pattern(SHAPE)
    table = N.two_point_nuc(cam, BAND, SHAPE, fp=fp, noise_free=True)
    np.testing.assert_array_equal(table.bad, fp.defective)  # all of them and only them (PRNU 3 % stays inside)
    img = np.arange(64.0 * 64).reshape(SHAPE)
    bad = np.zeros(SHAPE, bool)
    bad[10, 10] = bad[0, 0] = True
    out = N.replace_bad_pixels(img, bad)
    assert out[10, 10] == np.median(np.delete(img[9:12, 9:12].ravel(), 4))
    assert out[0, 0] == np.median([img[0, 1], img[1, 0], img[1, 1]])
    assert np.all(out[~bad] == img[~bad])


def _views(cam, signal_e, shape, n, reps, exact, fp):
    return np.stack([N.averaged_frames(cam, signal_e, shape, n, 100 * r, fp, exact=exact) for r in range(reps)])


@pytest.mark.slow  # thousands of frames drawn one by one: make test, not the 90 s inner loop
def test_a_view_drawn_from_its_moments_has_the_mean_and_variance_of_averaged_frames():
    """The calibration's averaged view (one draw per pixel from the exact Poisson-through-non-linearity moments and
    the dithered rounding's 1/12) against the mean of n frames drawn one by one, pixel by pixel over repeated views:
    an independent computation of the same statistic. A strong non-linearity (5 % with a 3 % spread) and a noise
    near 1 DN make each term count: the non-linearity's 4 c mu^2 is ~10 % of the variance, the 1/12 ~5 %."""
    cam = _camera(adc_bits=12, adc_offset_dn=200.0, conversion_gain_uv_per_e=0.05, prnu_percent=3.0,
                  nonlinearity_percent=5.0, nonlinearity_spread_percent=3.0, dsnu_e=300.0)
    shape, n, reps = (6, 6), 4, 1500
    fp = cam.fixed_pattern(shape)
    s = 0.5 * cam.digital.full_well_e
    ro = cam.digital
    _, noise, dark = N.uniform_exposure(cam, s, shape)
    mean, sigma, normal = ro.frame_moments_dn(np.full(shape, s), dark, cam.read_sigma_e(noise), fp)
    assert normal.all() and 1.0 < sigma.min() < 3.0
    fast, slow = _views(cam, s, shape, n, reps, False, fp), _views(cam, s, shape, n, reps, True, fp)
    se = np.sqrt((fast.var(0) + slow.var(0)) / reps)
    assert np.abs(fast.mean(0) - slow.mean(0)).max() < 4.5 * se.max()
    assert np.abs(slow.mean(0) - mean).max() < 4.5 * se.max()  # the moments' mean is the frames' mean
    # variance, pooled over the pixels (relative error ~ sqrt(2 / (reps * pixels)) = 0.6 %)
    ratio = float(np.mean(fast.var(0) / slow.var(0)))
    assert ratio == pytest.approx(1.0, abs=0.025)
    assert float(np.mean(slow.var(0) / ((sigma**2 + 1 / 12) / n))) == pytest.approx(1.0, abs=0.025)


@pytest.mark.parametrize("full_scale", [0.5, 2.0])  # x the full well's signal: the ADC or the well clips first
def test_defective_and_clipping_pixels_read_their_codes(full_scale):
    """Dead and hot pixels read their constant codes; a charge at the full well (a clipped mixture, not a normal
    variable) is drawn frame by frame: means of n integer codes (the 1/n lattice), the others' views are not; a code
    past the ADC's top reads the top code."""
    fs_v = full_scale * 5e6 * 1e-6  # the full well 5e6 e- at 1 uV/e-
    cam = _camera(adc_bits=12 if full_scale < 1 else 14, adc_offset_dn=100.0, prnu_percent=40.0, dead_pixel_rate=0.05,
                  hot_pixel_rate=0.05, adc_full_scale_v=fs_v)  # the same LSB in e- (4 x the range, 4 x the codes)
    fp = cam.fixed_pattern((16, 16))
    ro = cam.digital
    s = 0.55 * ro.full_well_e * min(full_scale, 1.0)
    _, noise, dark = N.uniform_exposure(cam, s, (16, 16))
    _, sigma, normal = ro.frame_moments_dn(np.full((16, 16), s), dark, cam.read_sigma_e(noise), fp)
    fast = N.averaged_frames(cam, s, (16, 16), 4, 5, fp)
    assert np.all(fast[fp.hot] == ro.max_dn) and np.all(fast[fp.dead] == 100.0) and not normal[fp.defective].any()
    on_lattice = np.isclose(4 * fast, np.rint(4 * fast), rtol=0, atol=1e-9)  # a mean of 4 integer codes
    charge = s * fp.gain + dark
    full = ~fp.defective & (charge + 6 * np.sqrt(charge) >= ro.full_well_e)
    assert full.any() == (full_scale > 1) and np.array_equal(full, ~normal & ~fp.defective)
    inside = normal & (100.0 + ro.dn_per_e * charge < ro.max_dn - 6 * sigma)
    assert on_lattice[full].all() and inside.any() and not on_lattice[inside].any()
    if full_scale > 1:  # the well clips: its code
        at = full & (charge >= ro.full_well_e)
        assert at.any() and np.allclose(fast[at], np.rint(100.0 + ro.dn_per_e * ro.full_well_e), atol=1.0)
    else:  # the ADC clips
        past = ~fp.defective & (100.0 + ro.dn_per_e * charge > ro.max_dn + 3)
        assert past.any() and np.allclose(fast[past], ro.max_dn, atol=1e-3)


@pytest.mark.slow  # thousands of frames drawn one by one: make test, not the 90 s inner loop
def test_a_view_whose_noise_is_below_one_code_carries_the_rounding_bias():
    """sigma = 0.26 DN a quarter code above an integer: the rounded codes' mean sits ~0.08 DN below the normal's
    mean (P(X > k + 1/2) - P(X < k - 1/2)); the view drawn from the summed moments carries it as the frame-by-frame
    average does, and their variances agree."""
    cam = _camera(adc_bits=12, adc_offset_dn=100.0)
    ro, shape, n, reps = cam.digital, (4, 4), 4, 600
    fp = cam.fixed_pattern(shape)
    _, noise, dark = N.uniform_exposure(cam, 1.0, shape)
    read = cam.read_sigma_e(noise)
    s = 1e5
    for _ in range(4):
        m = ro.frame_moments_dn(np.full(shape, s), dark, read, fp)[0].mean()
        s += (np.floor(m) + 0.25 - m) / ro.dn_per_e
    mean, sigma, normal = ro.frame_moments_dn(np.full(shape, s), dark, read, fp)
    assert normal.all() and 0.2 < sigma.mean() < 0.35 and np.allclose(mean % 1.0, 0.25, atol=1e-6)
    fast, slow = _views(cam, s, shape, n, reps, False, fp), _views(cam, s, shape, n, reps, True, fp)
    assert abs(fast.mean() - slow.mean()) < 4 * np.sqrt(2 * slow.var() / fast.size)
    assert mean.mean() - fast.mean() > 0.05
    assert float(np.mean(fast.var(0)) / np.mean(slow.var(0))) == pytest.approx(1.0, abs=0.1)


@pytest.mark.parametrize("end", ["top", "bottom"])
def test_a_view_within_its_noise_of_the_adc_s_range_end_is_drawn_clipped(end):
    """Half a sigma inside the top code (or code 0), a frame clips often: the mean of clipped codes sits ~0.2 sigma
    inside the unclipped mean (E min(X, top) for a normal X); the view must carry that bias, as the frame-by-frame
    draw does."""
    top = end == "top"
    cam = _camera(adc_bits=12, adc_offset_dn=100.0 if top else 0.0, adc_full_scale_v=None if top else 0.05)
    ro, shape, n, reps = cam.digital, (4, 4), 4, 400
    fp = cam.fixed_pattern(shape)
    _, noise, dark = N.uniform_exposure(cam, 1.0, shape)
    read = cam.read_sigma_e(noise)
    edge, s = (ro.max_dn, 0.5 * ro.full_well_e) if top else (0.0, 0.0)
    inward = -1.0 if top else 1.0
    for _ in range(4):  # the mean code half a (its own) sigma inside the end
        sigma = ro.frame_moments_dn(np.full(shape, s), dark, read, fp)[1].mean()
        s = (edge + inward * 0.5 * sigma - ro.spec.adc_offset_dn) / ro.dn_per_e - dark
    mean, sigma, normal = ro.frame_moments_dn(np.full(shape, s), dark, read, fp)
    assert normal.all() and np.allclose(mean, edge + inward * 0.5 * sigma, atol=0.02)
    fast, slow = _views(cam, s, shape, n, reps, False, fp), _views(cam, s, shape, n, reps, True, fp)
    assert 0.0 <= fast.min() and fast.max() <= ro.max_dn
    assert abs(fast.mean() - slow.mean()) < 4 * np.sqrt(2 * slow.var() / fast.size)
    assert inward * (fast.mean() - mean.mean()) > 0.15 * sigma.mean()  # the clipping's bias is there


def test_the_rounded_code_s_moments_three_ways_agree():
    """The rounding's Fourier series, the sum over codes and the dithered closed form are independent computations of
    the same two moments: equal where their regimes overlap (a grid of means across one code, noises 0.2-3 DN)."""
    from mitsuba_ir.camera.readout import clipped_code_moments, rounded_normal_moments

    m = 1000.0 + np.linspace(0.0, 1.0, 41)[:, None] * np.ones((1, 12))
    sd = np.ones((41, 1)) * np.linspace(0.2, 3.0, 12)[None, :]
    fm, fv = rounded_normal_moments(m, sd)
    sm, sv = clipped_code_moments(m, sd, 16383.0)
    assert np.abs(fm - sm).max() < 1e-9 and np.abs(fv - sv).max() < 1e-9
    big = sd >= 1.0
    assert np.abs(sm - m)[big].max() < 1e-7 and np.abs(sv - (sd**2 + 1 / 12))[big].max() < 1e-7
    assert np.abs(sm - m)[sd < 0.35].max() > 0.05  # below one code the rounding biases the mean
    cam = _camera(adc_bits=14)
    cm, cv = cam.digital.code_moments(m, sd)  # the dispatch: each regime where it belongs
    assert np.abs(cm - sm).max() < 1e-7 and np.abs(cv - sv).max() < 1e-7
