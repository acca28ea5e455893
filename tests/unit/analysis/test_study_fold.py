"""The study's FPA sums taken in the spectrum (analysis.study.blurred_fpa_sum) against the spatial route they replace
(irfft2, crop, fpa_sum): the same numbers for both alignments and a grid that the oversampling does not divide."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.fft as sfft

from mitsuba_ir.analysis.study import blurred_fpa_sum, fold_padding
from mitsuba_ir.camera.pipeline import fpa_sum


@pytest.mark.parametrize("alignment", ["edge_center", "det_center"])
@pytest.mark.parametrize("pad", [(112, 90), (110, 90)])
def test_the_folded_fpa_sum_is_the_spatial_one(alignment, pad):
    rng = np.random.default_rng(3)
    H, W, os_ = 64, 48, 4
    img = rng.random((3, H, W)).astype(np.float32)
    spec = sfft.rfft2(img, s=pad, axes=(1, 2))
    fy, fx = np.meshgrid(np.fft.fftfreq(pad[0]), np.fft.rfftfreq(pad[1]), indexing="ij")
    spec = spec * np.exp(-40.0 * (fx**2 + fy**2)).astype(np.float32)[None]  # a blur
    want = fpa_sum(sfft.irfft2(spec, s=pad, axes=(1, 2))[:, :H, :W], os_, alignment)
    got = blurred_fpa_sum(spec, pad, (H, W), os_, alignment)
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=0, atol=2e-6 * np.abs(want).max())


def test_fold_padding_is_fast_and_divisible():
    for py in (1000, 1610, 1701, 2047):
        p = fold_padding((py, 77), 4)
        assert p[1] == 77 and p[0] >= py and p[0] % 4 == 0 and sfft.next_fast_len(p[0], real=True) == p[0]


@pytest.mark.parametrize("alignment", ["edge_center", "det_center"])
@pytest.mark.parametrize("pad", [(112, 90), (110, 90)])
def test_the_fpa_sum_from_a_band_of_the_spectrum_is_the_spatial_one(alignment, pad):
    """A spectrum that is zero beyond a band (the optics' cutoff): its kept rows and first columns alone give the
    FPA sums of the whole blurred image (the camera's band, ``kept_band``)."""
    from mitsuba_ir.camera.pipeline import kept_band

    rng = np.random.default_rng(5)
    H, W, os_ = 64, 48, 4
    img = rng.random((2, H, W)).astype(np.float32)
    dx = 1.0
    ky, my, mx, fx, fy = kept_band(pad, dx, 0.21)  # cycles per pixel: well inside Nyquist
    full = sfft.rfft2(img, s=pad, axes=(1, 2))
    gy, gx = np.meshgrid(np.fft.fftfreq(pad[0], dx), np.fft.rfftfreq(pad[1], dx), indexing="ij")
    otf = np.clip(1.0 - np.hypot(gx, gy) / 0.21, 0.0, None).astype(np.float32)  # zero beyond the cutoff
    spec = full * otf[None]
    assert np.abs(spec[:, :, mx + 1:]).max() == 0 and np.abs(np.delete(spec, ky, axis=1)).max() == 0
    want = fpa_sum(sfft.irfft2(spec, s=pad, axes=(1, 2))[:, :H, :W], os_, alignment)
    got = blurred_fpa_sum(spec[:, ky, :mx + 1], pad, (H, W), os_, alignment, rows=ky)
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=0, atol=2e-6 * np.abs(want).max())


@pytest.mark.parametrize("windowed", [True, False])
def test_a_unit_layer_is_the_layer_over_its_reflectivity_on_the_box_of_its_nonzero_pixels(windowed):
    """The study's per-unit layers (analysis.study.unit_layer) on their bounding box, from a render's windowed layer
    or a stacked cube: the whole frame divided by the render's reflectivity, the box the nonzero pixels' own."""
    from mitsuba_ir.analysis.study import unit_layer
    from mitsuba_ir.io.spectral_exr import SpectralImage, lazy_layers, windowed_layer

    rng = np.random.default_rng(5)
    H, W = 40, 50
    frame = np.zeros((3, H, W), np.float32)
    frame[0, 12:20, 9:30] = rng.random((8, 21)) + 0.1  # bins with different supports: the box is their union
    frame[2, 15:27, 20:33] = rng.random((12, 13)) + 0.1
    win = frame[:, 5:35, 4:45]  # the render's crop window: wider than the nonzero pixels
    layer = windowed_layer(win, slice(5, 35), slice(4, 45), (H, W)) if windowed else frame
    img = SpectralImage(np.array([4e-6, 4.1e-6, 4.2e-6]), lazy_layers({"": frame + 1, "diffuse": layer}))
    u = unit_layer(img, "diffuse", 0.3)
    assert u.box == (12, 27, 9, 33) and u.shape == (H, W)
    want = frame / np.float32(0.3)
    np.testing.assert_array_equal(u.full(), want)
    for r, c in ((12, 9), (26, 32), (11, 9), (20, 40), (0, 0)):
        np.testing.assert_array_equal(u.at(r, c), want[:, r, c].astype(np.float64))
