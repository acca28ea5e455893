"""The outline quadrature's point set (mitsuba_ir.kernel.inspect.subpixel_net): a (0, m, 2)-net in base 2, each
shifted copy uniform in the pixel, so that a straight edge's covered fraction is exact in expectation and within
1 / N per pixel where the grid rounds it to 1 / n_sub."""
import numpy as np
import pytest

from mitsuba_ir.kernel.inspect import subpixel_net


@pytest.mark.parametrize("m", [2, 4, 6])
def test_every_elementary_interval_holds_one_point(m):
    n = 2**m
    pts = subpixel_net(n, (0.0, 0.0))
    for a in range(m + 1):  # intervals of 2^-a x 2^-(m - a)
        ix = np.floor(pts[:, 0] * 2**a).astype(int)
        iy = np.floor(pts[:, 1] * 2 ** (m - a)).astype(int)
        counts = np.bincount(ix * 2 ** (m - a) + iy, minlength=n)
        assert np.all(counts == 1), (a, counts)


def test_a_straight_edge_is_within_one_over_n_and_exact_on_average():
    """Covered fraction of the half-plane x > e (a limb along the pixel's rows or columns): each shifted net within
    1 / N of 1 - e; over shifts its mean equals 1 - e (unbiased); the 4 x 4 grid's midpoint rule rounds it (0.19 of a
    pixel -> 0.25, the fault that biased wide spots by +1.5 K)."""
    rng = np.random.default_rng(3)
    n = 64
    for e in (0.81, 0.5, 0.123, 0.9999):
        fr = []
        for _ in range(400):
            p = subpixel_net(n, rng.random(2))
            for axis in (0, 1):
                f = float(np.mean(p[:, axis] > e))
                assert abs(f - (1 - e)) <= 1.0 / n + 1e-12
                fr.append(f)
        assert abs(np.mean(fr) - (1 - e)) < 4 * (1.0 / n) / np.sqrt(len(fr)) + 1e-4
    grid = (np.arange(4) + 0.5) / 4
    assert np.mean(grid > 0.81) == 0.25  # the grid's rounding, which the net removes


def test_points_lie_in_the_pixel_and_the_count_must_be_a_power_of_two():
    p = subpixel_net(16, (0.999, 0.5))
    assert p.shape == (16, 2) and np.all((p >= 0) & (p < 1))
    with pytest.raises(ValueError, match="power of 2"):
        subpixel_net(48, (0, 0))
