"""Error bars that hold.  The forward model's quadrature against the renderer's own coverage, the render's measured
Monte Carlo variance against the scatter between independent renders, and the parametric retrieval's stated
1-sigma against its errors on cases the code was not tuned on (their spot widths, temperatures and integration
times chosen before the code was run on them)."""
import warnings

import numpy as np
import pytest

from mitsuba_ir.analysis import inversion as I
from mitsuba_ir.analysis.forward import TargetGeometry
from mitsuba_ir.render.core import render_scene
from mitsuba_ir.scene.shipped import HERE


def _render(band, film, seed, spp=4, **d):
    return render_scene(HERE / f"detec_{band}.xml", None, {"film_size": film, **d}, spp=spp, bins=4, seed=seed).image


@pytest.fixture(scope="module")
def two_renders(mi_spectral):
    return [_render("mwir", 256, s, peak_temperature=1000.0, sigma=0.35) for s in (1, 2)]


@pytest.mark.slow
def test_outline_quadrature_matches_the_renderers_coverage(two_renders):
    """The target's covered area on the crop (sum of the traced coverage, render pixels) equals the render's own
    coverage pass (alpha, 64 random samples per pixel: its Monte Carlo error from the per-pixel binomial variance)
    within 4 of that error; the n_sub x n_sub grid alone does not (at n_sub 2 it drops the limb's 0.2-pixel sliver:
    the fault behind the wide spots' fixed offsets)."""
    img = two_renders[0]
    x0, y0, w, h = img.header.crop
    a = np.asarray(img.extra["A"], float)[y0:y0 + h, x0:x0 + w]
    sd = np.sqrt(np.sum(a * (1 - a) / 64.0))
    net = TargetGeometry.from_image(img, n_sub=2).coverage().sum()
    grid = TargetGeometry.from_image(img, n_sub=2, refine=0).coverage().sum()
    assert abs(net - a.sum()) < 4 * sd, (net, a.sum(), sd)
    assert abs(grid - a.sum()) > 10 * sd, (grid, a.sum(), sd)


@pytest.mark.slow
def test_emission_variance_predicts_the_scatter_between_renders(two_renders):
    """Two renders with other seeds: their emission layers differ pixel by pixel with variance v1 + v2, the sum of
    what each states (``emission_variance``, from one degree of freedom per pixel: compare sums, the per-pixel ratio
    has no mean): sum (E1 - E2)^2 / sum (v1 + v2) over the film is 1 within 0.35 (3 x its spread over pixels, a
    bootstrap sd of 0.09-0.13 measured on three pairs: a variance off by the groups' factor 2 reads 0.5 or 2)."""
    e1, e2 = (np.asarray(i.layers["emission"], float) for i in two_renders)  # full films: crops may differ by a pixel
    v1, v2 = (np.asarray(i.layers["emission_variance"], float) for i in two_renders)
    ok = (v1 + v2) > 0
    assert ok.sum() > 5000
    ratio = np.sum((e1 - e2)[ok] ** 2) / np.sum((v1 + v2)[ok])
    assert ratio == pytest.approx(1.0, abs=0.35), ratio


# (peak K, spot sigma m, integration time s): narrow / wide, cool / hot, short / long; not the cases of the docs' table
UNTUNED = [(700.0, 0.15, 5e-4), (1000.0, 0.3, 2e-3), (600.0, 0.08, 1e-3), (900.0, 0.25, 2.5e-4)]


@pytest.fixture(scope="module")
def coverages(mi_spectral):
    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for peak, sigma, tint in UNTUNED:
            per = []
            for r, seed in enumerate((11, 12)):
                imgs = [_render(b, 256, seed, peak_temperature=peak, sigma=sigma) for b in ("mwir", "lwir")]
                per.append(I.coverage(*imgs, 5, tint, "parametric", seed=300 + 50 * r))
            out.append(I.pooled(per, f"{peak:g} K, {sigma:g} m, {tint * 1e3:g} ms"))
    return out


@pytest.mark.slow
def test_parametric_uncertainty_covers_its_error_on_untuned_cases(coverages):
    """Four cases x 2 renders x 5 noisy frame pairs: pooled, the stated 2-sigma holds >= 90 % of the errors and the
    mean |error| / sigma lies in 0.4 .. 1.3 (0.80 for an exact Gaussian sigma); no case is off by itself (its mean
    |error| / sigma <= 2: before, wide spots stood at 4.5-5.7 with 0 % coverage).  Every term is finite, the
    render's Monte Carlo term is measured, and the quadrature converged."""
    pool = I.pooled(coverages).summary()
    assert pool["within_2_sigma"] >= 0.90, [c.summary() for c in coverages]
    assert 0.4 <= pool["mean_abs_error_over_sigma"] <= 1.3, [c.summary() for c in coverages]
    for c in coverages:
        s = c.summary()
        assert s["mean_abs_error_over_sigma"] <= 2.0, s
        assert all(np.all(np.isfinite(v)) for v in c.terms_k.values())
        assert np.all(c.terms_k["render_monte_carlo"] > 0)
        assert c.quadrature_converged(), c.extra
