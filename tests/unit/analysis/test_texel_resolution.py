"""The inverse method's resolution bound (:func:`mitsuba_ir.analysis.inversion.texels.texel_deficit`): how far the
hottest uniform texel lies below a spot's point peak, against an independent closed form and its limits."""
import numpy as np
import pytest
from scipy.special import erf

from mitsuba_ir.analysis.inversion.spots import GAUSSIAN, HEATED
from mitsuba_ir.analysis.inversion.texels import texel_deficit


def _box_mean(centre, half, sigma, x0):
    """Mean of exp(-(x - x0)^2 / (2 sigma^2)) over [centre - half, centre + half] (closed form)."""
    a, b = (centre - half - x0) / (np.sqrt(2) * sigma), (centre + half - x0) / (np.sqrt(2) * sigma)
    return (erf(b) - erf(a)) * np.sqrt(np.pi / 2) * sigma / (2 * half)


def _closed_form(rise, sigma, hz, hl, n=64):
    """E over the centre's position of rise * (1 - max over texels of the Gaussian's texel mean), separable: the
    maximum of a product of positive per-axis means is the product of the per-axis maxima."""
    off = (np.arange(n) + 0.5) / n - 0.5
    k = np.arange(-1, 2)
    mz = np.array([_box_mean(k * hz, hz / 2, sigma, o * hz).max() for o in off])
    ml = np.array([_box_mean(k * hl, hl / 2, sigma, o * hl).max() for o in off])
    return rise * np.mean(1.0 - np.outer(mz, ml))


@pytest.mark.parametrize("sigma, hz, hl", [(0.035, 0.0658, 0.0658), (0.05, 0.03, 0.06), (0.02, 0.01, 0.01)])
def test_the_gaussian_deficit_matches_the_closed_form(sigma, hz, hl):
    theta = [900.0, 300.0, sigma, 0.0, 0.0, 0.5]
    got = texel_deficit(GAUSSIAN, theta, hz, hl, n_offsets=16, n_points=32)
    assert got == pytest.approx(_closed_form(600.0, sigma, hz, hl), rel=5e-3)


def test_the_deficit_vanishes_with_the_texel_and_grows_with_it():
    theta = [900.0, 300.0, 0.035, 0.0, 0.0, 0.5, 0.05, np.log(3.0)]  # heated law: elliptical, heavy flanks
    d = [texel_deficit(HEATED, theta, h) for h in (0.1, 0.05, 0.02, 0.005)]
    assert all(a > b for a, b in zip(d, d[1:]))
    assert d[-1] < 0.01 * 600.0 and d[0] > 0.3 * 600.0
    # second order in the texel size, as a mean over a box is (h^2 / 24 per axis, and the centre's offset)
    assert d[-2] / d[-1] == pytest.approx(16.0, rel=0.15)
    assert texel_deficit(HEATED, [500.0, 500.0] + theta[2:], 0.05) == 0.0  # no rise, no deficit


def test_bad_texel_sizes_are_refused():
    with pytest.raises(ValueError, match="texel"):
        texel_deficit(GAUSSIAN, [900.0, 300.0, 0.03, 0, 0, 0.5], float("nan"))
