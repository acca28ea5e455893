"""The camera's PNG preview (Pillow, cubehelix colours): the colour scheme against matplotlib's, and the picture
showing each map pixel for pixel in those colours."""
import numpy as np
import pytest

from mitsuba_ir.report.preview import CUBEHELIX, NO_DATA_RGB, colourise, cubehelix, preview_png


def test_cubehelix_is_matplotlibs_and_its_luminance_rises():
    mpl = pytest.importorskip("matplotlib")
    x = np.linspace(0.0, 1.0, 256)
    ref = mpl.colormaps["cubehelix"](x)[:, :3]  # matplotlib's own implementation, default parameters
    assert CUBEHELIX == {"start": 0.5, "rotations": -1.5, "hue": 1.0, "gamma": 1.0}
    np.testing.assert_allclose(cubehelix(x, **CUBEHELIX), ref, atol=1.5 / 255)
    lum = cubehelix(x) @ np.array([0.30, 0.59, 0.11])  # Green's luminance weights
    assert np.all(np.diff(lum) > 0) and lum[0] == 0.0 and lum[-1] == pytest.approx(1.0)


def test_preview_shows_each_map_in_its_colours(tmp_path):
    from PIL import Image

    rng = np.random.default_rng(2)
    a = rng.uniform(1.0, 1e4, (40, 50))
    a[3, 4] = -1.0  # nothing to show on a log scale
    b = np.linspace(0.0, 1.0, 30 * 30).reshape(30, 30)
    out = preview_png({"a": a, "b": b}, tmp_path / "p.png", "title", log=True)
    img = np.asarray(Image.open(out).convert("RGB"))
    rgb_a, vmin, vmax, is_log = colourise(a, log=True)
    assert is_log and vmax == a.max() and vmin == a[a > 0].min()
    assert tuple(rgb_a[3, 4]) == NO_DATA_RGB
    # find panel a (upscaled by 384 // 50 = 7) in the picture: its top-left block is a's (0, 0) pixel
    k = 384 // 50
    big = np.repeat(np.repeat(rgb_a, k, axis=0), k, axis=1)
    hits = [(y, x) for y in range(img.shape[0] - big.shape[0]) for x in range(0, 40)
            if np.array_equal(img[y:y + k, x:x + k], big[:k, :k])]
    assert hits, "panel a not found"
    y, x = hits[0]
    assert np.array_equal(img[y:y + big.shape[0], x:x + big.shape[1]], big)
    # the brightest pixel wears the scale's top colour
    top = np.round(cubehelix(1.0) * 255).astype(np.uint8)
    r, c = np.unravel_index(np.argmax(a), a.shape)
    assert np.array_equal(img[y + r * k, x + c * k], top)
