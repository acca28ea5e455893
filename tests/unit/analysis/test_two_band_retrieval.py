"""Temperature retrieval (thesis section 4.3): forward model against the camera, the ideal radiometric case,
apparent temperatures, and the estimator on a rendered scene."""
import numpy as np
import pytest
from _images import uniform_image as _uniform

from mitsuba_ir.analysis import retrieval as RT


def test_forward_model_is_the_cameras_signal(mi_spectral):
    """The estimator's S_b(T, eps) equals run_camera's signal for a uniform field (an independent code path:
    the camera blurs, integrates and sums the FPA pixels)."""
    from mitsuba_ir.camera.pipeline import run_camera

    for band, det in (("mwir", "insb"), ("lwir", "hgcdte")):
        img = _uniform(567.0, 0.74, band)
        cam = run_camera(img, det, 1e-3)
        m = RT.BandModel.from_image(img, det, 1e-3)
        assert float(cam.signal_e[10, 10]) == pytest.approx(float(m.signal(567.0, 0.74, case=3)), rel=2e-6)


def test_ideal_radiometric_case_is_recovered_exactly():
    """Section 4.3.1: irradiances of T = 567 K, eps = 0.74 in both bands -> T_eff = 567 K, eps' = 0.74."""
    m1 = RT.BandModel.from_image(_uniform(567.0, 0.74, "mwir"), "insb", 1e-3)
    m2 = RT.BandModel.from_image(_uniform(567.0, 0.74, "lwir"), "hgcdte", 1e-3)
    for case in RT.CASES:
        s1, s2 = m1.signal(567.0, 0.74, case), m2.signal(567.0, 0.74, case)
        T, e = RT.fit_thesis(s1, s2, m1, m2, case)
        assert float(T) == pytest.approx(567.0, rel=1e-9) and float(e) == pytest.approx(0.74, rel=1e-9)
    # a grid of truths, including the blackbody corner
    Ts, es = np.meshgrid([300.0, 567.0, 800.0, 1200.0], [0.1, 0.5, 1.0])
    T, e = RT.fit_thesis(m1.signal(Ts, es), m2.signal(Ts, es), m1, m2)
    np.testing.assert_allclose(T, Ts, rtol=1e-8)
    np.testing.assert_allclose(e, es, rtol=1e-7)


def test_apparent_temperatures_and_the_cases():
    """eps = 1 inverts exactly with its own case; leaving the atmosphere out of the estimator (case 1 on case-3
    data, tau_atm 0.6) underestimates the temperature, as the thesis found (fig. 4.14)."""
    m1 = RT.BandModel.from_image(_uniform(800.0, 1.0, "mwir"), "insb", 1e-3)
    m2 = RT.BandModel.from_image(_uniform(800.0, 1.0, "lwir"), "hgcdte", 1e-3)
    s1, s2 = m1.signal(800.0, 1.0, 3), m2.signal(800.0, 1.0, 3)
    assert float(RT.apparent_temperature(s1, m1, case=3)) == pytest.approx(800.0, rel=1e-10)
    assert float(RT.apparent_temperature((s1, s2), (m1, m2), case=3)) == pytest.approx(800.0, rel=1e-8)
    t1 = float(RT.apparent_temperature(s1, m1, case=1))
    assert 500.0 < t1 < 800.0
    with pytest.raises(ValueError, match="case must be one of"):
        m1.signal(300.0, 1.0, case=4)




def test_axis_profile_scales_by_the_scenes_body_separation():
    """The axis runs from the spot's film position to the body point's, which lies body_separation_m along it: the
    3-D missile's 7.48 m, or the thesis' 37-pixel body pixel on its flat target plane (a *_flat.xml render)."""
    from mitsuba_ir.config.scenario import DEFAULT
    from mitsuba_ir.io.spectral_exr import SpectralImage

    for name, sep in (("detec_mwir.xml", DEFAULT.body_separation_m), ("detec_mwir_flat.xml", DEFAULT.thesis_body_separation_m)):
        img = SpectralImage(np.array([3.8e-6]), {}, attrs={
            "mitsubaIR.hotspotFilm_px": [512.0, 512.0], "mitsubaIR.bodyFilm_px": [512.0, 364.0],
            "mitsubaIR.oversampling": 4.0, "mitsubaIR.scene": name, "mitsubaIR.range_m": 15794.0,
            "mitsubaIR.imagePlanePixel_m": 6.25e-6, "mitsubaIR.binEdges_nm": [3400.0, 4200.0]})
        p = RT.axis_profile(img, z_range_m=(-1.0, sep + 0.5))
        i = list(p["rows"]).index(364 // 4)  # the FPA row of the body point
        assert p["z_m"][i] == pytest.approx(sep * (1 - 2.0 / 148.0), abs=sep * 4.0 / 148.0)


def test_bounded_fit_is_the_least_squares_optimum():
    """fit_bounded (eps' in closed form per T, T by grid + golden section, all pixels at once) against an independent
    solver: scipy's bounded least_squares from three starts per pixel, on noisy two-band signals that mostly admit no
    exact solution.  Its cost is never higher, and where the costs agree the temperatures agree to 1e-6."""
    from scipy.optimize import least_squares

    m1 = RT.BandModel.from_image(_uniform(567.0, 0.74, "mwir"), "insb", 1e-3)
    m2 = RT.BandModel.from_image(_uniform(567.0, 0.74, "lwir"), "hgcdte", 1e-3)
    rng = np.random.default_rng(7)
    n = 30
    T0, e0 = rng.uniform(250, 1500, n), rng.uniform(0.05, 1.0, n)
    s1 = m1.signal(T0, e0) * rng.lognormal(0, 0.3, n)
    s2 = m2.signal(T0, e0) * rng.lognormal(0, 0.3, n)
    Tb, Eb = RT.fit_bounded(s1, s2, m1, m2, 3)
    assert np.all((Eb >= 0) & (Eb <= 1) & (Tb >= RT.T_RANGE_K[0]) & (Tb <= RT.T_RANGE_K[1]))

    def cost(T, E, a, b):
        return (m1.signal(T, E, 3) / a - 1) ** 2 + (m2.signal(T, E, 3) / b - 1) ** 2

    for i in range(n):
        best = None
        for x0 in ([300.0, 0.2], [800.0, 0.5], [2000.0, 0.9]):
            sol = least_squares(lambda p: [m1.signal(p[0], p[1], 3) / s1[i] - 1, m2.signal(p[0], p[1], 3) / s2[i] - 1],
                                x0=x0, bounds=([RT.T_RANGE_K[0], 0.0], [RT.T_RANGE_K[1], 1.0]), x_scale=[100.0, 0.1],
                                xtol=1e-12, ftol=1e-12)
            if best is None or sol.cost < best.cost:
                best = sol
        cb, cl = float(cost(Tb[i], Eb[i], s1[i], s2[i])), float(cost(*best.x, s1[i], s2[i]))
        assert cb <= cl + 1e-12, (i, cb, cl)
        if abs(cb - cl) < 1e-12:
            assert Tb[i] == pytest.approx(best.x[0], rel=1e-6)


def test_thesis_fit_treats_every_pixel_on_its_own():
    """fit_thesis on an image of noisy pixels (some with an exact solution, most without) equals fit_thesis on each
    pixel alone: the bounded fallback, solved for all infeasible pixels at once, writes each estimate back to its
    own pixel; the image's shape is kept."""
    m1 = RT.BandModel.from_image(_uniform(567.0, 0.74, "mwir"), "insb", 1e-3)
    m2 = RT.BandModel.from_image(_uniform(567.0, 0.74, "lwir"), "hgcdte", 1e-3)
    rng = np.random.default_rng(11)
    T0, e0 = rng.uniform(300, 1200, (4, 5)), rng.uniform(0.1, 1.0, (4, 5))
    s1 = m1.signal(T0, e0) * rng.lognormal(0, 0.2, (4, 5))
    s2 = m2.signal(T0, e0) * rng.lognormal(0, 0.2, (4, 5))
    T, E = RT.fit_thesis(s1, s2, m1, m2)
    assert T.shape == (4, 5) and E.shape == (4, 5)
    for idx in np.ndindex(4, 5):
        t, e = RT.fit_thesis(s1[idx], s2[idx], m1, m2)
        assert float(t) == pytest.approx(T[idx], rel=1e-7) and float(e) == pytest.approx(E[idx], rel=1e-7, abs=1e-9)
    assert 0 < np.sum(E == 1.0) + np.sum(E == 0.0) < 20  # both kinds of pixel are present


def test_the_thesis_methods_truth_is_the_renders_own_spot():
    """The truth of ``retrieve --method thesis`` comes from the render: its shipped scene's defaults under its
    recorded -D values (a 650 K render's truth is 650 K, not the default scenario's 800 K); a scene that is not
    shipped falls back to the scenario, and says so."""
    from mitsuba_ir.analysis.retrieval import render_spot
    from mitsuba_ir.io.header import RenderHeader

    base = dict(oversampling=1.0, image_plane_pixel_m=25e-6, range_m=15794.0, bin_edges_nm=(3400.0, 4200.0))
    hot = render_spot(RenderHeader(**base, scene="detec_mwir.xml", defines="peak_temperature=650;sigma=0.3"))
    assert (hot["peak_temperature_k"], hot["sigma_m"], hot["body_temperature_k"]) == (650.0, 0.3, 300.0)
    assert "-D" in hot["source"]
    plain = render_spot(RenderHeader(**base, scene="detec_lwir.xml"))
    assert plain["peak_temperature_k"] == 800.0 and plain["source"] == "scene detec_lwir.xml"
    other = render_spot(RenderHeader(**base, scene="my_target.xml", defines="peak_temperature=1100"))
    assert other["peak_temperature_k"] == 1100.0 and other["source"].startswith("scenario")


def test_the_cli_line_names_what_each_uncertainty_is():
    """The inverse method's 1-sigma is said to be the posterior with the prior, and the parametric model's
    Cramer-Rao bound is printed for the parametric method only (it says nothing about the inverse estimate)."""
    from mitsuba_ir.cli.retrieve import result_line

    sm = {"peak_temperature_k": 801.2, "peak_temperature_uncertainty_k": 8.39, "emissivity": 0.5,
          "emissivity_uncertainty": 0.01, "true_peak_temperature_k": 800.0, "rms_error_along_axis_k": 3.0,
          "thesis_rms_error_along_axis_k": 90.0, "crb_peak_temperature_k": 0.18}
    inv, par = result_line(sm, "inverse"), result_line(sm, "parametric")
    assert "CRB" not in inv and "posterior with the smoothness prior" in inv and "+- 8.4 K" in inv
    assert "CRB of the parametric model 0.18 K" in par and "posterior" not in par
