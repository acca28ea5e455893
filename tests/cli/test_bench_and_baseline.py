"""The thesis-method baseline against the renderer, the Pareto front, and `mitsuba-ir bench --quick`."""
import csv
import dataclasses
import subprocess
import sys

import numpy as np
import pytest


def test_pareto_front_is_the_set_of_non_dominated_points():
    from mitsuba_ir.analysis.bench import pareto

    rng = np.random.default_rng(5)
    pts = [tuple(p) for p in rng.uniform(0.1, 10.0, (40, 2))]
    front = set(pareto(pts))

    def dominated(i):
        return any(pts[j][0] <= pts[i][0] and pts[j][1] <= pts[i][1] and pts[j] != pts[i] for j in range(len(pts)))

    assert front and all(not dominated(i) for i in front)
    assert all(dominated(i) for i in set(range(len(pts))) - front)


def test_block_error_is_the_rms_relative_error_of_the_block():
    from mitsuba_ir.analysis.bench import block_error

    ref = np.full((10, 10), 4.0)
    sig = ref.copy()
    sig[4:7, 4:7] *= 1.03  # 9 of the 25 pixels 3 % high
    assert block_error(sig, ref, (5, 5)) == pytest.approx(0.03 * np.sqrt(9 / 25))
    assert block_error(sig, ref, (0, 0)) == 0.0  # clipped at the corner, away from the change


@pytest.mark.slow
def test_thesis_baseline_agrees_with_the_render_and_frames_the_same_pixels(mi_spectral):
    """The NumPy baseline (analytic cylinder, closed-form emission, diffuse and mirror-specular radiance) against the
    Mitsuba render of the shipped scene (faceted mesh, Monte Carlo passes): the same named pixels and film
    positions, the same coverage, and per-bin radiance summed over the fully covered FPA pixels within 4 standard
    errors of the render's noise (an independent ray tracer and radiometry; 64 spp)."""
    from mitsuba_ir.analysis.baseline import thesis_radiance
    from mitsuba_ir.camera.pipeline import fpa_sum
    from mitsuba_ir.camera.pixels import named_pixels
    from mitsuba_ir.config.scenario import DEFAULT
    from mitsuba_ir.render.core import render_scene
    from mitsuba_ir.scene.shipped import resolve

    r = render_scene(resolve("detec_mwir"), None, {"film_size": 512}, spp=64, bins=4, seed=3).image
    x0, y0, w, h = (int(v) for v in r.attrs["mitsubaIR.crop"])
    b = thesis_radiance("mwir", film_size=512, bins=4, n_sub=(8, 16), window=(x0, y0, w, h))
    assert {k: v.rc for k, v in named_pixels(r).items()} == {k: v.rc for k, v in named_pixels(b).items()}
    np.testing.assert_allclose(b.attrs["mitsubaIR.hotspotFilm_px"], r.attrs["mitsubaIR.hotspotFilm_px"], atol=1e-3)
    np.testing.assert_allclose(b.attrs["mitsubaIR.bodyFilm_px"], r.attrs["mitsubaIR.bodyFilm_px"], atol=1e-3)
    cov_r, cov_b = r.extra["A"].sum(), b.extra["A"].sum()
    assert abs(cov_b / cov_r - 1) < 3e-3
    os_ = 2
    full = fpa_sum(b.extra["A"].astype(float), os_) / os_**2 > 0.999
    Fr = fpa_sum(r.radiance.astype(float), os_)[:, full]
    Fb = fpa_sum(b.radiance.astype(float), os_)[:, full]
    mean = Fr.sum(axis=1) / Fb.sum(axis=1)
    # the sums are dominated by the hot spot's few pixels: their standard error from the residuals, not from N
    se = np.sqrt(((Fr - mean[:, None] * Fb) ** 2).sum(axis=1)) / Fb.sum(axis=1)
    assert np.all(np.abs(mean - 1) < 4 * se + 2e-4), (mean - 1, se)
    # pixel by pixel (equal weights, so the body counts): the mean ratio less its Jensen bias var(ratio)
    ratio = Fr / Fb
    rel = ratio.mean(axis=1) - ratio.var(axis=1) - 1
    se_px = ratio.std(axis=1) / np.sqrt(ratio.shape[1])
    assert np.all(np.abs(rel) < 4 * se_px + 1e-4), (rel, se_px)
    # the check has teeth: a baseline with rho_d 0.25 instead of 0.3 (so eps 0.55) fails it in every bin
    b2 = thesis_radiance("mwir", film_size=512, bins=4, n_sub=(8, 16), window=(x0, y0, w, h),
                         sc=dataclasses.replace(DEFAULT, rho_diff=0.25))
    mean2 = Fr.sum(axis=1) / fpa_sum(b2.radiance.astype(float), os_)[:, full].sum(axis=1)
    assert np.all(np.abs(mean2 - 1) > 4 * se + 2e-4), (mean2 - 1, se)


@pytest.mark.slow
def test_bench_quick_runs_and_writes_its_files(tmp_path):
    out = tmp_path / "b"
    p = subprocess.run([sys.executable, "-m", "mitsuba_ir.cli.main", "-q", "bench", "--quick", "-o", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    rows = list(csv.DictReader((out / "bench.csv").open()))
    assert rows[0]["camera"] == "thesis" and len(rows) >= 3
    for r in rows:
        vals = [float(r[k]) for k in ("cpu_total_s", "ratio_to_baseline", "err_hot_spot", "err_body", "err_background")]
        assert np.all(np.isfinite(vals)) and float(r["cpu_total_s"]) > 0
    assert (out / "bench.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "machine" in (out / "bench.json").read_text()
    # the commands as whole processes beside the thesis' method as a process: every route timed, and one process
    # (simulate) costs less than two (render, then camera reading the EXR back)
    proc = {r["route"]: r for r in csv.DictReader((out / "bench_processes.csv").open())}
    from mitsuba_ir.analysis.bench import INDEPENDENT_ROUTE, independent_script

    # the independent script of the thesis' method (outside the package) is timed where it is there
    indep = {INDEPENDENT_ROUTE} if independent_script() else set()
    assert set(proc) == {"render + camera", "simulate", "simulate --no-png", "thesis method (python -m)"} | indep
    for k in indep:
        assert float(proc[k]["ratio_to_independent_script"]) == 1.0
        assert float(proc["simulate"]["ratio_to_independent_script"]) == pytest.approx(
            float(proc["simulate"]["cpu_s"]) / float(proc[k]["cpu_s"]), rel=2e-3)
    cpu = {k: float(r["cpu_s"]) for k, r in proc.items()}
    assert all(v > 0.1 for v in cpu.values()) and float(proc["thesis method (python -m)"]["ratio_to_thesis_method_process"]) == 1.0
    assert cpu["simulate"] < cpu["render + camera"]
    assert float(proc["simulate"]["ratio_to_thesis_method_process"]) == pytest.approx(
        cpu["simulate"] / cpu["thesis method (python -m)"], rel=2e-3)


@pytest.mark.slow
def test_the_shipped_mesh_is_fine_enough_at_the_hot_spot_and_256_facets_are_not(mi_spectral, tmp_path):
    """The cause of the former hot-spot error floor: the facets lie inside the circle, so the hits move along the
    inclined line of sight and the spot's steep gradient turns that into signal. Emission of the traced mesh (the
    render's own hits, 8 x 8 rays per render pixel) against the analytic cylinder at the same ray positions, summed
    over the 5 x 5 FPA pixels round the hot spot: the shipped 2048-facet mesh within 2e-5 (measured 5.6e-6 at
    1024^2), a 256-facet mesh beyond 5e-4 (measured 9.1e-4)."""
    import math

    from mitsuba_ir.analysis.baseline import thesis_radiance
    from mitsuba_ir.analysis.forward import TargetGeometry
    from mitsuba_ir.camera.pipeline import fpa_sum
    from mitsuba_ir.camera.pixels import named_pixels
    from mitsuba_ir.config.scenario import DEFAULT as sc
    from mitsuba_ir.render.core import render_scene
    from mitsuba_ir.scene.geometry import cylinder, write_ply
    from mitsuba_ir.scene.shipped import resolve

    r = render_scene(resolve("detec_mwir"), None, {"film_size": 512}, spp=1, bins=2).image
    x0, y0, w, h = (int(v) for v in r.attrs["mitsubaIR.crop"])
    hr, hc = named_pixels(r)["hot spot"].rc
    sl = (slice(hr - 2, hr + 3), slice(hc - 2, hc + 3))
    b = thesis_radiance("mwir", film_size=512, bins=2, n_sub=8, window=(x0, y0, w, h))
    ref = fpa_sum(b.layers["emission"].astype(float).sum(0), 2)[sl]

    def traced(defines):
        g = TargetGeometry.from_image(r, n_sub=8, defines=defines, refine=0, rule="midpoint")  # the baseline's rays
        st, rel = g.spot_truth, g.p - g.spot_center
        r2 = (rel**2).sum(1) - (rel @ g.spot_normal) ** 2
        T = np.where(g.n @ g.spot_normal > 0, st["body_temperature_k"] + (st["peak_temperature_k"] - st["body_temperature_k"])
                     * np.exp(-r2 / (2 * st["sigma_m"] ** 2)), st["body_temperature_k"])
        E = np.zeros(r.radiance.shape)
        E[:, y0:y0 + h, x0:x0 + w] = g.emission(T)
        return fpa_sum(E.sum(0), 2)[sl]

    assert np.abs(traced(None) / ref - 1).max() < 2e-5
    coarse = cylinder(sc.target_radius_m, sc.target_length_m, 256, caps=True, phase_rad=-math.pi / 2 + math.pi / 256)
    coarse.apply_translation([0.0, 0.0, 0.5 * sc.target_length_m - sc.hotspot_height_m])
    path = write_ply(coarse, tmp_path / "coarse.ply")
    assert np.abs(traced({"mesh": str(path)}) / ref - 1).max() > 5e-4
