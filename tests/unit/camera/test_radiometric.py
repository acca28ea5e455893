"""A real array's codes back to electrons (camera/radiometric.py) on presets' arrays: the mean conversion unbiased
where the NUC's chord is not, and the variance it states per pixel equal to the measured scatter of converted noisy
frames about the truth, at temperatures the calibration never saw (inside and outside the NUC's two)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mitsuba_ir.camera import nuc as N
from mitsuba_ir.camera.model import CameraModel
from mitsuba_ir.camera.radiometric import radiometric_calibration
from mitsuba_ir.config.readout import preset
from mitsuba_ir.config.scenario import DEFAULT
from tests._images import uniform_image

SHAPE = (64, 64)


def _camera(name, band, det, tau):
    p = preset(name)
    sc = dataclasses.replace(DEFAULT, **p.scenario)
    cam = CameraModel.for_image(uniform_image(300.0, 1.0, band), det, tau, sc, readout=p.readout)
    b = sc.bands[band]
    return cam, (b.lo_m, b.hi_m)


@pytest.fixture(scope="module", params=[("mwir_insb_14bit", "mwir", "insb", 1e-3, (280.0, 380.0, 450.0)),
                                        ("lwir_mct_14bit", "lwir", "hgcdte", 1.25e-4, (280.0, 380.0))],
                ids=["mwir", "lwir"])
def calibrated(request):
    name, band, det, tau, temps = request.param
    cam, b = _camera(name, band, det, tau)
    fp = cam.fixed_pattern(SHAPE)
    table = N.two_point_nuc(cam, b, SHAPE, 0, fp)
    return cam, b, fp, table, radiometric_calibration(cam, b, table, SHAPE, 0, fp), temps


def test_the_mean_conversion_is_unbiased_where_the_chord_is_not(calibrated):
    cam, b, fp, table, rc, temps = calibrated
    for T in temps:
        S = N.flat_field_signal_e(cam, b, T)
        C = table.gain * N.flat_level_dn(cam, b, T, SHAPE, fp) + table.offset_dn
        mean_code = float(C[rc.good].mean())
        chord = rc.signals_e[0] + (mean_code - rc.levels_dn[0]) * (rc.signals_e[1] - rc.signals_e[0]) / (
            rc.levels_dn[1] - rc.levels_dn[0])
        err = float(rc.to_electrons(C)[rc.good].mean()) - S
        # the fit's error is the levels' noise, extrapolated: within 4 of its stated sigmas (over 6 calibration
        # seeds: |err| / sigma <= 2.0); the chord's bias is the non-linearity's (50-800 sigma in the MWIR preset,
        # 1-3 sigma in the LWIR one): where it stands out of the noise the fit removes it
        sigma = float(np.sqrt(np.sum((rc.level_sensitivity(S) * np.array(rc.level_sigma_dn)) ** 2)))
        assert abs(err) < 4 * sigma and abs(err) < 6e-4 * S, (T, err, sigma)
        if abs(chord - S) > 10 * sigma:
            assert abs(err) < 0.05 * abs(chord - S), (T, err, chord - S)


def test_the_stated_variance_is_the_measured_scatter_of_converted_frames(calibrated):
    cam, b, fp, table, rc, temps = calibrated
    for T in temps:
        S = N.flat_field_signal_e(cam, b, T)
        raw = N.flat_frames(cam, b, T, SHAPE, 8, 991, fp)
        err = rc.to_electrons(table.apply(raw))[:, rc.good] - S
        stated = float(cam.noise(S)["total"]) ** 2 + float(rc.variance_e2(S))
        # 8 x ~4000 pixels: the variance's own scatter ~1 %; the stated one within 6 %; without the fixed pattern's
        # residual the scatter is not explained (a third larger at the hot end)
        assert np.mean(err**2) == pytest.approx(stated, rel=0.06), T
    temporal = float(cam.noise(S)["total"]) ** 2
    assert np.mean(err**2) > 1.3 * temporal


@pytest.mark.parametrize("bits, signal_e", [(12, 1e4), (14, 1e6)])  # a noise of 0.1 and of 3.3 codes
def test_a_view_s_stated_error_is_the_scatter_of_frame_averages_about_their_codes(bits, signal_e):
    """view_error_dn2 against n frames drawn one by one: the variance over 4096 pixels (a 10 % PRNU spreading their
    means over many codes) of each pixel's 4-frame average about its noise-free code. Below one code of noise the
    rounding's bias per pixel dominates (~1/12, not (sigma^2 + 1/12) / n); above it, it averages out."""
    from mitsuba_ir.camera.radiometric import view_error_dn2
    from mitsuba_ir.config.readout import ReadoutSpec
    from mitsuba_ir.io.header import RenderHeader

    hdr = RenderHeader(oversampling=4.0, image_plane_pixel_m=6.25e-6, range_m=15794.0, bins=2, focal_length_m=6.0,
                       bin_edges_nm=(3400.0, 3800.0, 4200.0), band_lo_m=3.4e-6, band_hi_m=4.2e-6)
    sc = dataclasses.replace(DEFAULT, cte=1.0, full_well_e=5e6)
    cam = CameraModel.for_header(hdr, "insb", 1e-3, sc, readout=ReadoutSpec(adc_bits=bits, adc_offset_dn=100.0,
                                                                            prnu_percent=10.0))
    shape, n = (64, 64), 4
    fp = cam.fixed_pattern(shape)
    avg = N.averaged_frames(cam, signal_e, shape, n, 3, fp, exact=True)
    _, noise, dark = N.uniform_exposure(cam, signal_e, shape)
    mean, sigma, _ = cam.digital.frame_moments_dn(np.full(shape, signal_e), dark, cam.read_sigma_e(noise), fp)
    measured = float(np.mean((avg - mean) ** 2))
    stated = view_error_dn2(cam, signal_e, n)
    assert measured == pytest.approx(stated, rel=0.06), (measured, stated, float(sigma.mean()))
    dithered = (float(np.mean(sigma**2)) + 1 / 12) / n
    if sigma.mean() < 1:
        assert stated > 1.5 * dithered  # what the old (sigma^2 + 1/12) / n missed
    else:
        assert stated == pytest.approx(dithered, rel=0.02)
