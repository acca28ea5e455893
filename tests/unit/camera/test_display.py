"""The display AGC: monotone maps to 8 bits; linear with tail rejection hits its percentiles; the plateau gives a
small hot target more grey levels than plain equalisation does."""
from __future__ import annotations

import numpy as np
import pytest

from mitsuba_ir.camera.display import agc, agc_linear, agc_plateau


def _scene():
    rng = np.random.default_rng(0)
    img = rng.normal(1000.0, 5.0, (128, 128))  # a uniform background
    img[60:68, 60:68] = np.linspace(1100.0, 5000.0, 64).reshape(8, 8)  # a small hot target
    return img


def test_linear_agc_maps_the_percentiles_to_the_ends_and_is_monotone():
    img = _scene()
    out = agc_linear(img, tail_percent=1.0)
    lo, hi = np.percentile(img, [1.0, 99.0])
    assert out.dtype == np.uint8 and out[img <= lo].max() == 0 and out[img >= hi].min() == 255
    order = np.argsort(img.ravel())
    assert np.all(np.diff(out.ravel()[order].astype(int)) >= 0)
    np.testing.assert_array_equal(agc_linear(img, limits=(900.0, 1100.0)),
                                  np.rint(np.clip((img - 900.0) * 255 / 200.0, 0, 255)).astype(np.uint8))


def test_plateau_equalisation_is_monotone_and_gives_the_target_more_levels():
    img = _scene()
    plain = agc_plateau(img, plateau=np.inf)  # no cap: classical histogram equalisation
    capped = agc_plateau(img, plateau=20.0)
    for out in (plain, capped):
        order = np.argsort(img.ravel())
        assert np.all(np.diff(out.ravel()[order].astype(int)) >= 0)
    target = img >= 1100.0
    assert len(np.unique(capped[target])) > 2 * len(np.unique(plain[target]))
    # plain equalisation spreads the pixels evenly over the grey levels
    assert abs(np.mean(plain) - 127.5) < 10


def test_bad_agc_settings_are_refused():
    with pytest.raises(ValueError, match="tail"):
        agc_linear(_scene(), tail_percent=60)
    with pytest.raises(ValueError, match="mode"):
        agc(_scene(), "gamma")
    assert agc(np.full((4, 4), 3.0)).max() == 0  # a flat frame: one grey


def _sequence(n=6):
    rng = np.random.default_rng(1)
    cube = rng.normal(1000.0, 5.0, (n, 64, 64))
    for i in range(n):
        cube[i, 26:38, 26:38] = 1500.0 + 400.0 * i  # a small target heating up (3.5 % of the pixels)
    return cube


@pytest.mark.parametrize("mode", ["linear", "plateau"])
def test_one_display_scale_for_a_sequence_is_monotone_and_inverts(mode):
    """The sequence's AGC: one monotone map for every frame (a hotter frame's target is brighter, not each frame
    stretched to 255), its inverse (the colour bar's labels) returning the value shown at each count."""
    from mitsuba_ir.camera.display import display_scale

    cube = _sequence()
    sc = display_scale(cube, mode)
    out = sc.apply(cube)
    order = np.argsort(cube.ravel())
    assert out.dtype == np.uint8 and np.all(np.diff(out.ravel()[order].astype(int)) >= 0)
    target = [int(f[31, 31]) for f in out]
    assert target == sorted(target) and target[0] < target[-2] < target[-1] == 255
    lv = np.array([10.0, 64.0, 128.0, 191.0, 250.0])
    back = np.interp(sc.value_at(lv), sc.values, sc.levels)  # value_at then the forward map: the count again
    np.testing.assert_allclose(back, lv, atol=1e-9)
    if mode == "linear":  # agc_linear with the sequence's percentiles as its limits
        lo, hi = np.percentile(cube, [0.5, 99.5])
        np.testing.assert_array_equal(out[2], agc_linear(cube[2], limits=(lo, hi)))
    else:  # the plateau keeps the large background from taking the grey levels: the target's frames get more of
        # them than plain equalisation (no cap) gives them
        plain = display_scale(cube, mode, plateau=np.inf).apply(cube)
        span = lambda d: int(d[-1, 31, 31]) - int(d[0, 31, 31])  # noqa: E731
        assert span(out) > 2 * span(plain) > 0
