"""The SNR study: named pixels, linear reuse vs brute force, thesis regression, Table 4.15,
the report in a browser.  Reduced resolution (film 512 = oversampling 2, few spp and bins) for CI."""
from __future__ import annotations

import math
import shutil
import subprocess

import numpy as np
import pytest

from mitsuba_ir.config.scenario import DEFAULT, ThesisSwitches

FILM = 512  # oversampling 2
SPP, BINS = 8, 4


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    from mitsuba_ir.analysis.study import Study

    return Study(tmp_path_factory.mktemp("study"), spp=SPP, bins=BINS, film_size=FILM)


# --------------------------------------------------------------------------- named pixels
@pytest.mark.slow
def test_hot_spot_pixel_is_the_thesis_pixel_and_holds_the_emission_peak(study):
    from mitsuba_ir.camera.pixels import named_pixels

    for band in ("mwir", "lwir"):
        img = study.render(band, "cylinder").image
        pix = named_pixels(img)
        assert pix["hot spot"].rc == DEFAULT.hotspot_pixel == (128, 128)  # thesis (129,129), 1-based
        # the render's own emission maximum (an independent reading of the image) lies in that pixel
        em = img.layers["emission"].sum(axis=0)
        y, x = np.unravel_index(np.argmax(em), em.shape)
        os_ = int(img.attrs["mitsubaIR.oversampling"])
        assert (y // os_, x // os_) == (128, 128)


@pytest.mark.slow
def test_projected_named_points_match_the_view_geometry(study):
    # body: 7.48 m up the axis, foreshortened by cos(elevation) -> 54 FPA pixels above the spot, same column
    img = study.render("mwir", "cylinder").image
    hx, hy = img.attrs["mitsubaIR.hotspotFilm_px"]
    bx, by = img.attrs["mitsubaIR.bodyFilm_px"]
    os_ = float(img.attrs["mitsubaIR.oversampling"])
    expect = DEFAULT.body_separation_m * math.cos(math.radians(DEFAULT.elevation_deg)) / DEFAULT.pixel_footprint_m
    assert (hy - by) / os_ == pytest.approx(expect, abs=1e-3)
    assert bx == pytest.approx(hx, abs=1e-3)
    assert (hx / os_, hy / os_) == pytest.approx((128.5, 128.5), abs=1e-4)  # centre of pixel (128, 128)


@pytest.mark.slow
def test_flat_target_body_pixel_is_the_thesis_pixel(study):
    from mitsuba_ir.camera.pixels import named_pixels

    pix = named_pixels(study.render("mwir", "flat").image)
    assert pix["hot spot"].thesis_label == "(129,129)"
    assert pix["body"].thesis_label == "(92,129)"
    assert pix["background"].thesis_label == "(92,92)"


@pytest.mark.slow
def test_background_pixel_is_clear_sky(study):
    from mitsuba_ir.camera.pixels import clear_radius_px, fpa_coverage, named_pixels

    for band in ("mwir", "lwir"):
        img = study.render(band, "cylinder").image
        bg = named_pixels(img)["background"]
        assert bg.thesis_label == "(92,92)"
        cov = fpa_coverage(img)
        yy, xx = np.nonzero(cov > 0)
        assert np.min(np.hypot(yy - bg.row, xx - bg.col)) > clear_radius_px(img)


@pytest.mark.slow
def test_background_moves_off_a_target_that_covers_it(study):
    from mitsuba_ir.camera.pixels import named_pixels

    img = study.render("mwir", "cylinder").image
    A = img.extra["A"].copy()
    A[170:190, 170:190] = 1.0  # pretend the target covers FPA pixels (85..95, 85..95) at oversampling 2
    import dataclasses

    moved = named_pixels(dataclasses.replace(img, extra={**img.extra, "A": A}))["background"]
    from mitsuba_ir.camera.pixels import clear_radius_px

    assert moved.row < 91 and moved.col < 91 and "moved" in moved.meaning
    assert math.hypot(85 - moved.row, 85 - moved.col) > clear_radius_px(img)  # nearest fake-covered pixel
    assert math.hypot(85 - (moved.row + 1), 85 - (moved.col + 1)) <= clear_radius_px(img)  # and no further


@pytest.mark.slow
def test_spot_blur_adds_under_one_percent_at_the_body_pixel(tmp_path):
    """The body pixel is defined where the spot and its blur add < 1 %: an independent pair of full
    simulations with and without the spot (eps = 1, the worst case), both bands."""
    from mitsuba_ir.camera.pipeline import run_camera
    from mitsuba_ir.camera.pixels import named_pixels
    from mitsuba_ir.render.core import render_scene
    from mitsuba_ir.scene.shipped import path as scene_path

    for band, det in (("mwir", "insb"), ("lwir", "hgcdte")):
        S = {}
        for peak in (800, 300):
            img = render_scene(scene_path(f"detec_{band}.xml"), None, {"film_size": FILM, "peak_temperature": peak,
                                                                      "rho_spec": 0, "rho_diff": 0}, spp=4, bins=2).image
            body = named_pixels(img)["body"].rc
            S[peak] = run_camera(img, det, 1e-3).signal_e[body]
        assert 0 < S[800] / S[300] - 1 < 0.01, band


# --------------------------------------------------------------------------- linear reuse
@pytest.mark.slow
def test_study_combination_equals_independent_full_simulations(study):
    """>= 6 configurations across the grid, every FPA pixel's SNR within 0.1 % of a full render +
    run_camera (different code: Dr.Jit scatter, float32, one render per configuration)."""
    from mitsuba_ir.analysis.study import verify

    cfg = [(0.0, 0.0), (0.0, 1.0), (0.5, 0.5), (0.1, 0.7), (0.3, 0.2), (0.2, 0.1)]
    out = verify(study, cfg[:4], bands=(("mwir", "insb"),)) + verify(study, cfg[2:], bands=(("lwir", "hgcdte"),))
    assert len(out) == 2 * 8
    worst = max(r["max_rel_snr_diff"] for r in out)
    assert worst < 1e-3, out
    # rho_diff = 0 with rho_spec > 0 takes the BSDF's specular-only sampling path, so the brute-force
    # render draws other random numbers: agreement to Monte Carlo noise (0.29 % at 8 spp, 0.14 % at 64)
    mc = verify(study, [(1.0, 0.0)], bands=(("mwir", "insb"),))
    assert max(r["max_rel_snr_diff"] for r in mc) < 6e-3, mc


@pytest.mark.slow
def test_snr_falls_with_reflectivity_and_rises_with_time(study):
    res = study.evaluate(ThesisSwitches())
    t1 = res.table("mwir", 1e-3, "hot spot")
    t0 = res.table("mwir", 0.125e-3, "hot spot")
    assert np.all(np.diff(t1[0, :]) < 0)  # more specular, less emission (eps = 1 - rho)
    assert np.all(t1[np.isfinite(t1)] > t0[np.isfinite(t0)])


# --------------------------------------------------------------------------- thesis regression
@pytest.mark.slow
def test_thesis_mode_insb_hot_spot_blackbody_cell_matches_table_4_3(study):
    res = study.evaluate(ThesisSwitches.all())
    snr = res.table("mwir", 1e-3, "hot spot")[0, 0]
    assert snr == pytest.approx(3557, rel=0.05)
    # and default mode is well below: the foreshortened 3-D spot (the study's breakdown: ~0.75)
    d = study.evaluate(ThesisSwitches()).table("mwir", 1e-3, "hot spot")[0, 0]
    assert 0.6 < d / 3557 < 0.85


@pytest.mark.slow
def test_tau_atm_switch_scales_target_signal_exactly(study):
    from mitsuba_ir.physics import atmosphere as atm_mod

    a = study.evaluate(ThesisSwitches(), configs=[(0.0, 0.0)])
    b = study.evaluate(ThesisSwitches(thesis_tau_atm=True), configs=[(0.0, 0.0)])
    # background pixel: path radiance only, unchanged; hot spot target part scales by 0.64 / 0.618
    def get(r, p, band):
        return next(x["signal_e"] for x in r.rows if x["pixel"] == p and x["band"] == band
                                      and x["integration_time_s"] == 1e-3)
    # (the background pixel also holds the target's diffraction tails, so it moves a little)
    assert get(b, "background", "mwir") == pytest.approx(get(a, "background", "mwir"), rel=5e-3)
    m = DEFAULT.bands["mwir"]
    s = 0.64 / atm_mod.default().band_mean("tau", m.lo_m, m.hi_m)
    assert 1.03 < s < 1.04
    ratio = (get(b, "hot spot", "mwir")) / get(a, "hot spot", "mwir")
    assert s * (1 - 0.01) < ratio < s  # target part scaled by s, path part (~0.1 %) not


def test_table_4_15_noise_terms_with_table_4_1_cutoffs():
    from mitsuba_ir.analysis.study import thesis_data
    from mitsuba_ir.camera.detectors import detector
    from mitsuba_ir.camera.noise import noise_terms

    th = thesis_data()["tables"]["4.15"]["noise_e"]
    for det in ("insb", "hgcdte"):
        for tau, col in ((0.125e-3, "0.125ms"), (1e-3, "1ms")):
            t = th[f"{det}_{col}"]
            nz = noise_terms(1e6, tau, detector(det), table_cutoffs=True)
            assert float(nz["fat_zero"]) == pytest.approx(t["fat_zero"], abs=0.5)
            assert float(nz["ktc"]) == pytest.approx(t["ktc"], abs=0.5)
            exceptions = {("hgcdte", "0.125ms", "johnson"), ("insb", "0.125ms", "dark")}
            for k, tol in (("johnson", 0.5), ("dark", None)):
                ours = float(nz[k])
                if (det, col, k) in exceptions:
                    continue
                if tol is None:  # printed to 1-2 significant digits
                    assert ours == pytest.approx(t[k], rel=0.05 if t[k] >= 0.05 else 0.04), (det, col, k, ours)
                else:
                    assert ours == pytest.approx(t[k], abs=tol), (det, col, k, ours)
    # the documented equation-vs-table exceptions, asserted as such
    j = float(noise_terms(1e6, 0.125e-3, detector("hgcdte"))["johnson"])
    assert j == pytest.approx(2077, abs=1) and j / th["hgcdte_0.125ms"]["johnson"] == pytest.approx(0.941, abs=2e-3)
    p1, p8 = (float(noise_terms(1e6, t, detector("insb"))["preamp"]) for t in (1e-3, 0.125e-3))
    assert p8 / p1 == pytest.approx(math.sqrt(8), rel=1e-12)  # eq. 3.47 falls with tau; the table rises 0.1 -> 0.3
    d8 = float(noise_terms(1e6, 0.125e-3, detector("insb"), table_cutoffs=True)["dark"])
    assert d8 == pytest.approx(2.02e-4, rel=0.01)  # sqrt(i tau) of the 1 ms value / sqrt(8); the table prints 2.4e-4
    # with the material models instead, the dark noise is 0.90 (InSb) and 0.92 (MCT) of the table-cutoff value
    for det in ("insb", "hgcdte"):
        a = float(noise_terms(1e6, 1e-3, detector(det))["dark"]) ** 2
        b = float(noise_terms(1e6, 1e-3, detector(det), table_cutoffs=True)["dark"]) ** 2
        assert 0.88 < math.sqrt(a / b) < 0.93  # dark noise: InSb 0.90, MCT 0.92 of the table-cutoff value


def test_thesis_tables_are_transcribed_consistently():
    from mitsuba_ir.analysis.study import thesis_table

    for band, tau in (("mwir", 1e-3), ("mwir", 0.125e-3), ("lwir", 1e-3), ("lwir", 0.125e-3)):
        for pixel in ("hot spot", "body", "background"):
            num, a = thesis_table(band, tau, pixel)
            assert np.isfinite(a).sum() == 66
            assert np.all(np.isfinite(a[np.add.outer(np.arange(11), np.arange(11)) <= 10]))
    # spot checks against the printed text
    assert thesis_table("mwir", 1e-3, "hot spot")[1][0, 0] == 3557
    assert thesis_table("lwir", 1e-3, "hot spot")[1][1, 0] == 1952
    assert thesis_table("lwir", 0.125e-3, "background")[1][10, 0] == 112


# --------------------------------------------------------------------------- outputs and the report
@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    from mitsuba_ir.analysis.study import run_study
    from mitsuba_ir.report.study import write_study

    out = tmp_path_factory.mktemp("study_out")
    summary = write_study(out, run_study(out / "cache", thesis=True, spp=4, bins=2, film_size=FILM))
    return out, summary


@pytest.mark.slow
def test_study_writes_csv_tables_ledger(study_dir):
    import csv

    out, summary = study_dir
    rows = list(csv.DictReader(open(out / "snr.csv")))
    assert len(rows) == 264 * 3
    assert {"band", "detector", "integration_time_s", "rho_spec", "rho_diff", "pixel", "snr", "signal_e", "noise_e",
            "photon_e", "johnson_e", "dark_e", "transfer_e", "fat_zero_e", "ktc_e", "preamp_e"} <= set(rows[0])
    for r in rows[:30]:  # SNR = signal / total noise, and total = quadrature sum of the seven terms
        terms = [float(r[k]) for k in ("photon_e", "johnson_e", "dark_e", "transfer_e", "fat_zero_e", "ktc_e", "preamp_e")]
        assert float(r["noise_e"]) == pytest.approx(math.sqrt(sum(t * t for t in terms)), rel=1e-5)
        assert float(r["snr"]) == pytest.approx(float(r["signal_e"]) / float(r["noise_e"]), rel=1e-5)
    md = (out / "tables_+table_cutoffs.md").read_text()
    for n in range(3, 16):
        assert f"Table 4.{n}" in md
    led = summary["ledger"]
    assert len(led) == 12
    _solar_noon_checks(summary)
    # the path-radiance attribution: a scale > 1 (our LOWTRAN7 backgrounds are darker than the thesis'),
    # reported in the report, and it moves the eps = 0 hot-spot cells towards the thesis' values
    d = summary["path_radiance_diagnostic"]
    assert d["mwir"]["path_scale"] > 1 and d["lwir"]["path_scale"] > 1
    page = (out / "report.html").read_text()
    assert "Path radiance (attribution, not a switch)" in page
    # provenance: in summary.json and as a visible block of the report (spp and bins of this run)
    prov = summary["provenance"]
    assert prov["software"].startswith("mitsuba-ir ") and prov["spp"] == "4" and prov["bins"] == "2"
    assert "<section id='provenance'>" in page and f"<td class='text'>{prov['created_utc']}</td>" in page
    # the template puts each cell where the CSV says: Table 4.3 (ours) row rho_diff, column rho_spec
    import re

    grid = page[page.index("<caption>Table 4.3: hot spot, insb, 1 ms (ours)</caption>"):]
    grid = grid[:grid.index("</table>")]
    cells = [re.findall(r"<td>([^<]*)</td>", tr) for tr in grid.split("<tr>")[2:]]
    assert len(cells) == 11 and all(len(c) == 11 for c in cells)
    hot = [r for r in rows if r["band"] == "mwir" and r["pixel"] == "hot spot" and float(r["integration_time_s"]) == 1e-3]
    assert len(hot) == 66
    for r in hot:
        i, j = round(float(r["rho_diff"]) * 10), round(float(r["rho_spec"]) * 10)
        assert abs(float(cells[i][j]) - float(r["snr"])) <= 0.5 + 1e-3, (i, j, cells[i][j], r["snr"])
    assert sum(c == "" for row in cells for c in row) == 121 - 66  # cells with rho_s + rho_d > 1 stay blank
    import csv as _csv

    th_rows = [r for r in _csv.DictReader(open(out / "tables_+table_cutoffs.csv")) if r["table"] == "4.3"
               and float(r["rho_spec"]) + float(r["rho_diff"]) > 0.999]
    raw = min(float(r["ratio"]) for r in th_rows)  # eps = 0 cells without the scale: ~0.78
    assert raw < 0.9 < d["mwir"]["hot_spot_ratio_ranges"]["4.3"]["eps_0"][0]
    for r in led:  # the product of the factors is finite and the closure is its definition
        assert r["closure"] == pytest.approx(r["product_of_factors"] / r["measured_factor"] - 1, rel=1e-12)
        if r["pixel"] == "hot spot":  # the switches' factors account for the default-to-thesis ratio to 3 %
            assert abs(r["closure"]) < 0.03, r
            assert r["ratio"]["default"] < r["ratio"]["+table_cutoffs"]  # the thesis' assumptions raise our SNRs


def _chromium():
    for c in ("chromium", "chromium-browser", "google-chrome"):
        p = shutil.which(c)
        if p:
            return p
    return None


@pytest.mark.slow
@pytest.mark.skipif(_chromium() is None, reason="no headless Chromium (tools/setup.sh installs Debian's chromium as root)")
def test_report_loads_in_headless_chromium(study_dir, tmp_path):
    out, _ = study_dir
    page = (out / "report.html").read_text()
    probe = ("<script>window.addEventListener('load',()=>{const im=[...document.images];"
             "const ok=im.filter(i=>i.complete&&i.naturalWidth>0).length;"
             "const t=document.querySelectorAll('div.table-group').length;"
             "const d=document.createElement('pre');d.id='probe';d.textContent='PROBE images='+im.length+' loaded='+ok+' tables='+t;"
             "document.body.appendChild(d);});</script>")
    test_page = tmp_path / "probe.html"
    test_page.write_text(page.replace("</body>", probe + "</body>"))
    cmd = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=10000", "--dump-dom", test_page.as_uri()]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120).stdout
    import re

    m = re.search(r"PROBE images=(\d+) loaded=(\d+) tables=(\d+)", dom)
    assert m, dom[-2000:]
    n, ok, tables = map(int, m.groups())
    assert n == 6 and ok == n  # every figure decodes
    assert tables == 13  # Tables 4.3-4.15
    for sec in ("ledger", "differences", "pixels", "figures", "tables"):
        assert f"id=\"{sec}\"" in dom or f"id='{sec}'" in dom


def test_radial_mtf_table_matches_the_closed_forms_on_the_2d_grid():
    from mitsuba_ir.camera.fftconv import rfft_frequencies
    from mitsuba_ir.camera.mtf import radial_mtf_stack, system_mtf

    opt = DEFAULT.optics()
    fx, fy = rfft_frequencies((512, 512), 25e-6 / 4)
    lam = np.array([3.4e-6, 8.5e-6, 12e-6])
    tab = radial_mtf_stack(lam, fx, fy, opt)
    ref = np.stack([system_mtf(l, fx, fy, opt) for l in lam])
    assert np.max(np.abs(tab - ref)) < 1e-5
    assert np.max(ref) == pytest.approx(1.0) and np.min(ref) == 0.0  # the grid spans the optical cutoff


@pytest.mark.slow
def test_flat_plane_closed_form_reflection_matches_its_mitsuba_render(tmp_path):
    """The study's closed-form reflection layers of the flat plane against Mitsuba's own reflection
    passes of the same scene (64 spp): mean over the fully covered pixels, every bin."""
    from mitsuba_ir.analysis.study import flat_reflection_units
    from mitsuba_ir.render.core import render_scene
    from mitsuba_ir.scene.builder import write_flat_scene

    for band in ("mwir", "lwir"):
        xml = write_flat_scene(tmp_path / band, band)
        img = render_scene(xml, None, {"film_size": 256, "rho_spec": 0.2, "rho_diff": 0.3}, spp=64, bins=4).image
        cf = flat_reflection_units(img)
        inside = img.extra["A"] > 0.9999
        assert inside.sum() > 1000
        for name, rho in (("diffuse", 0.3), ("specular", 0.2)):
            got = img.layers[name][:, inside].mean(axis=1)
            want = rho * cf[name][:, inside].mean(axis=1)
            assert np.max(np.abs(got / want - 1)) < 3e-3, (band, name, got / want)


def _solar_noon_checks(summary):
    """The solar path radiance of the thesis' stated noon (LOWTRAN7 IEMSCT 2), measured against the gap it was
    thought to close: the thesis' background at the mirror cell (rho_s = 1, no emission or diffuse light from the
    target) needs our path radiance x1.41 (MWIR) and x1.30 (LWIR); solar scattering multiplies the MWIR path
    radiance to space by the band-mean ratio of LOWTRAN's two atmospheres (an independent computation) -- far more
    than 1.41 -- and the LWIR one by < 1.001. So it does not close the gap: it overshoots in the MWIR and is
    absent in the LWIR."""
    from mitsuba_ir.io import lowtran7
    from mitsuba_ir.physics.sun import thesis_noon

    d = summary["path_radiance_diagnostic"]
    assert 1.3 < d["mwir"]["path_scale_mirror_cell"] < 1.5 and 1.2 < d["lwir"]["path_scale_mirror_cell"] < 1.4
    if not lowtran7.available()[0]:
        assert "unavailable" in d["mwir"]["solar_noon"]
        return
    noon = lowtran7.engagement(sun=thesis_noon())
    dry = lowtran7.engagement()
    for band, lo, hi in (("mwir", 3.4e-6, 4.2e-6), ("lwir", 8.5e-6, 12e-6)):
        ratio = noon.band_mean("path_space", lo, hi) / dry.band_mean("path_space", lo, hi)
        assert d[band]["solar_noon"]["path_factor_band"] == pytest.approx(ratio, rel=1e-6)
    assert d["mwir"]["solar_noon"]["path_factor_band"] > 1.5 * d["mwir"]["path_scale_mirror_cell"]
    assert d["lwir"]["solar_noon"]["path_factor_band"] < 1.001
    for r in summary["ledger"]:
        if r["band"] == "lwir":
            assert abs(r["solar_factor_on_thesis"] - 1) < 2e-3, r
        elif r["pixel"] == "background":  # MWIR clear sky: path radiance only, x the solar factor (~2.3-2.9)
            assert r["solar_factor_on_thesis"] > 1.5, r


@pytest.mark.slow
def test_background_pixel_is_chosen_by_the_system_psf(study):
    """Default mode: the background pixel holds < 1 % target light (emitted or reflected, through the PSF) at every
    cell of every band and time, and it is not closer to the spot than the geometric three-Airy-radii pixel (which
    ignores turbulence and the PSF's wings). --thesis keeps the thesis' (92, 92), where the MWIR spot's wings add several per cent at eps = 1 (measured 7.8 %)."""
    from mitsuba_ir.camera.pixels import named_pixels
    from mitsuba_ir.config.scenario import ThesisSwitches

    res = study.evaluate(ThesisSwitches())
    for band in ("mwir", "lwir"):
        rows = [r for r in res.rows if r["band"] == band and r["pixel"] == "background"]
        assert len(rows) == 66 * 2 and max(r["target_light_fraction"] for r in rows) < 0.01
        geo = named_pixels(study.render(band, "cylinder").image, study.alignment, study.sc)
        hr, hc = geo["hot spot"].rc
        bg = res.pixels[band]["background"]
        assert math.hypot(bg.row - hr, bg.col - hc) >= math.hypot(geo["background"].row - hr, geo["background"].col - hc)
        assert "system PSF" in bg.meaning
    th = study.evaluate(ThesisSwitches.all(), configs=[(0.0, 0.0)], taus=(1e-3,))
    mw = next(r for r in th.rows if r["band"] == "mwir" and r["pixel"] == "background")
    assert (mw["row"], mw["col"]) == (91, 91) and 0.03 < mw["target_light_fraction"] < 0.15


@pytest.mark.slow
@pytest.mark.parametrize("geometry", ["cylinder", "flat"])
def test_blurred_components_match_the_whole_frame_route(study, geometry):
    """The study's FPA rates (the optics' band of each bounding box's spectrum; the path and the flat plane's
    reflections as coefficients times the blurred coverage) against an independent route: each component written
    out as a whole (K, H, W) image -- the path as A L_p,target + (1 - A) L_p,space -- transformed on the whole
    padded grid in float64 with the MTF evaluated there in closed form, summed to FPA pixels in space."""
    import scipy.fft as sfft

    from mitsuba_ir.analysis.study import BASE_RHO, _support_padding, flat_reflection_units, fold_padding
    from mitsuba_ir.camera import mtf as M
    from mitsuba_ir.camera.fftconv import rfft_frequencies
    from mitsuba_ir.camera.model import CameraModel
    from mitsuba_ir.camera.pipeline import fpa_sum

    band, det = "lwir", "hgcdte"
    br = study.render(band, geometry)
    img, h = br.image, br.image.header
    K, H, W = img.radiance.shape
    pad = fold_padding(_support_padding(img), h.oversampling)
    cam = CameraModel.for_header(h, det, scenario=study.sc, optics=study.optics)
    lam = np.asarray(img.wavelength_m, float)
    gq = cam.image_gain(lam) * cam.photon_rate(lam, h.bin_widths_nm, h.image_plane_pixel_m)
    fx, fy = rfft_frequencies(pad, h.image_plane_pixel_m)
    pix = M.detector_mtf(fx, fy, h.fpa_pixel_pitch_m) * M.sampling_mtf(fx, fy, h.fpa_pixel_pitch_m)
    A = np.asarray(img.extra["A"], np.float64)
    lp_t, lp_s = np.asarray(h.path_radiance_target), np.asarray(h.path_radiance_space)
    names = ["path", "emission", "diffuse", "specular"]
    # the per-unit layers from the render's own whole-frame layers (not the study's crops of them)
    rs, rd = (0.0, 0.0) if geometry == "flat" else BASE_RHO
    refl = flat_reflection_units(img, study.sc) if geometry == "flat" else \
        {"diffuse": np.asarray(img.layers["diffuse"]) / rd, "specular": np.asarray(img.layers["specular"]) / rs}
    emission = np.asarray(img.layers["emission"]) / (1.0 - rs - rd)
    for k in (0, K - 1):
        otf = M.system_mtf(lam[k], fx, fy, study.optics)
        whole = {"path": A * lp_t[k] + (1 - A) * lp_s[k],
                 "emission": np.asarray(emission[k], np.float64),
                 "diffuse": np.asarray(refl["diffuse"][k], np.float64),
                 "specular": np.asarray(refl["specular"][k], np.float64)}
        for v in (False, True):
            got = study.rates(band, geometry, v)
            for name in names:
                e = (whole[name] - (lp_s[k] if name == "path" else 0.0)) * gq[k]
                blurred = sfft.irfft2(sfft.rfft2(e, s=pad) * otf * (pix if v else 1.0), s=pad)[:H, :W]
                want = fpa_sum(blurred, h.oversampling, study.alignment)
                uniform = gq[k] * lp_s[k] * round(h.oversampling) ** 2 if name == "path" else 0.0
                # the blurred part against its own peak (the path's uniform part would hide its errors)
                np.testing.assert_allclose(got[name][k] - uniform, want, rtol=0, atol=2e-5 * np.abs(want).max(),
                                           err_msg=f"{geometry} {name} bin {k} pixel_mtf {v}")
