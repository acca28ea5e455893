"""Retrieval that works: the forward model against the render and the camera, the parametric and
non-parametric estimators against the truth and the Cramer-Rao bound, the Jacobian against finite differences,
and `mitsuba-ir retrieve --method parametric|inverse` end to end.  Reduced scenario: film 512^2 (oversampling 2),
4 bins, 4 spp, the default DETEC geometry and materials, 0.125 ms frames."""
import json
import subprocess
import warnings

import numpy as np
import pytest

from mitsuba_ir.analysis import forward as F
from mitsuba_ir.analysis import inversion as I
from mitsuba_ir.analysis.inversion import texels as TX
from mitsuba_ir.physics.bins import Bins
from mitsuba_ir.render.core import render_scene
from mitsuba_ir.scene.shipped import HERE as SHIPPED

SCENES = SHIPPED
TAU = 1.25e-4


@pytest.fixture(scope="module")
def renders(tmp_path_factory, mi_spectral):
    d = tmp_path_factory.mktemp("inv")
    out = {}
    for band in ("mwir", "lwir"):
        r = render_scene(SCENES / f"detec_{band}.xml", d / f"{band}.exr", {"film_size": 512}, spp=4, bins=4, seed=7)
        out[band] = r.image
    out["dir"] = d
    return out


@pytest.fixture(scope="module")
def problem(renders):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return I.TwoBandProblem.from_images(renders["mwir"], renders["lwir"], TAU, seed=0)


@pytest.mark.slow
def test_band_planck_table_against_quadrature():
    """The 1/T table of bin-mean Planck radiance agrees with direct quadrature to 5e-6, its derivative (the
    segment slope, exactly the derivative of the interpolated values the fits use) with a central difference of
    the quadrature to 2e-3; with tau = 1 the means equal Bins.mean (an independent routine)."""
    from mitsuba_ir.physics.radiometry import planck

    bp = F.BandPlanck(3.4e-6, 4.2e-6, 4)
    T = np.array([150.0, 300.0, 567.0, 800.0, 1500.0, 3000.0])
    b, db = bp(T, derivative=True)
    np.testing.assert_allclose(b, bp.direct(T), rtol=5e-6)
    fd = (bp.direct(T + 0.01) - bp.direct(T - 0.01)) / 0.02
    np.testing.assert_allclose(db, fd, rtol=2e-3)  # the table's segment slope (consistent with its values)
    bins = Bins(3.4e-6, 4.2e-6, 4)
    for t in (300.0, 800.0):
        ref = bins.mean(lambda lam: planck(lam, t) * 1e-9)
        np.testing.assert_allclose(bp(np.array([t]))[:, 0], ref, rtol=1e-6)
    with pytest.raises(ValueError, match="temperature outside"):
        bp(np.array([np.nan]))
    # at the table's own nodes the build equals planck()'s quadrature to rounding, the LWIR and a short band where
    # exp overflows at the coldest nodes (B < 1e-300 of its peak: 0, as planck() returns, and no warning)
    for band in (bp, F.BandPlanck(8e-6, 12e-6, 4), F.BandPlanck(0.9e-6, 1.1e-6, 2)):
        tn = 1.0 / band.u[[0, 1, 777, 10000, len(band.u) - 2, len(band.u) - 1]]
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            got = band(tn)
            ref = band.direct(tn)
        np.testing.assert_allclose(got, ref, rtol=1e-11, atol=2e-300)  # (the table floors ln B at 1e-300)


def test_geometry_rebuilds_the_renders_own_scene(mi_spectral, tmp_path):
    """The render records its -D values (mitsubaIR.defines) and the traced geometry uses them: a render with
    rho_spec 0.4, rho_diff 0.4 gets the Kirchhoff emissivity 1 - 0.8 = 0.2 at near-normal hits, not the
    default material's 0.5."""
    r = render_scene(SCENES / "detec_mwir.xml", None, {"film_size": 256, "rho_spec": 0.4, "rho_diff": 0.4}, spp=1,
                     bins=1)
    assert "rho_spec=0.4" in r.image.attrs["mitsubaIR.defines"]
    g = F.TargetGeometry.from_image(r.image)
    facing = (g.n @ np.array([0.0, -1.0, 0.0])) > 0.9
    assert np.median(g.eps[0, facing]) == pytest.approx(0.2, abs=2e-3)
    g5 = F.TargetGeometry.from_image(r.image, defines={"film_size": 256})
    assert np.median(g5.eps[0, facing]) == pytest.approx(0.5, abs=2e-3)


@pytest.mark.slow
def test_camera_operator_equals_the_full_frame_camera(renders):
    """The window operator (kernel of the camera's periodised PSF summed over an FPA pixel, small FFT) reproduces
    run_camera's full-frame blur + FPA sum to 2e-5 relative on every window pixel, both bands; its gathered
    matrix columns equal the operator applied to single-pixel images."""
    from mitsuba_ir.camera.pipeline import run_camera

    for band, det in (("mwir", "insb"), ("lwir", "hgcdte")):
        im = renders[band]
        op = F.CameraOperator(im, det, TAU)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cam = run_camera(im, det, TAU)
        rs, cs = F.window_slices(op)
        s = op(F.crop_of(im, im.radiance) - op.bg[:, None, None]) + op.s_bg
        np.testing.assert_allclose(s, cam.signal_e[rs, cs], rtol=2e-5)
        k, (r, c) = 1, (37, 11)
        delta = np.zeros((op.K, op.crop[3], op.crop[2]))
        delta[k, r, c] = 1.0
        col = op.point_matrix(k, np.array([r]), np.array([c]))[:, 0]
        np.testing.assert_allclose(col, op(delta).ravel(), rtol=1e-7, atol=1e-9 * np.abs(col).max())


@pytest.mark.slow
def test_geometry_emission_reproduces_the_rendered_emission_layer(renders, problem):
    """Per-hit Planck x directional emissivity of the traced sub-pixel rays, averaged per pixel, against the
    Monte Carlo emission layer of the render (first-hit self-emission with tau_atm inside each bin): the mean
    per-pixel ratio over fully covered pixels, corrected for its Jensen bias, is 1 within 4 standard errors (and
    2e-3) in every bin of both bands."""
    for b in problem.bands:
        g = b.geometry
        t = problem.hotspot_temperature(g, I.truth_theta(problem))
        model = g.emission(t)
        layer = F.crop_of(b.image, b.image.layers["emission"]).astype(float)
        full = g.coverage() > 0.999
        # mean of the per-pixel ratios, less its Jensen bias: for a noisy layer X = mu (1 + d), E[m / X] =
        # (m / mu)(1 + var d) to second order, and var(m / X) = (m / mu)^2 var d
        r = model[:, full] / layer[:, full]
        rel = r.mean(axis=1) - r.var(axis=1) - 1.0
        se = r.std(axis=1) / np.sqrt(full.sum())
        assert np.all(np.abs(rel) < np.maximum(4 * se, 1e-4)), (rel, se)
        assert np.all(np.abs(rel) < 2e-3)


@pytest.mark.slow
def test_parametric_fit_is_exact_on_its_own_model(renders, problem):
    """Ideal case: frames made by the forward model at a known, off-default spot (no noise) are fitted back to
    1e-4 K / 1e-6 m from the data-driven start."""
    theta = np.array([950.0, 310.0, 0.25, 0.03, -0.02, 0.6])
    import copy

    Q = copy.copy(problem)
    Q.bands = [copy.copy(b) for b in problem.bands]
    for b in Q.bands:
        b.data = b.model(problem.hotspot_temperature(b.geometry, theta), theta[5], problem.eps0)
        b.mask = np.ones_like(b.data, bool)
    res = I.fit_parametric(Q)
    err = np.abs(res.x - theta)
    assert np.all(err <= [1e-4, 1e-4, 1e-6, 1e-6, 1e-6, 1e-6]), (res.x, err)


@pytest.mark.slow
def test_parametric_fit_meets_the_target_and_its_uncertainty_is_the_scatter(problem):
    """Noisy 0.125 ms frames: the peak within 2 K of 800 K; the Fisher 1-sigma equals the Cramer-Rao bound at the
    truth within 10 %; over 20 noise draws the scatter of the peak agrees with the Fisher 1-sigma (chi-square
    interval of a 20-sample standard deviation: 0.65 .. 1.4) and the mean is within 2 K."""
    truth = I.truth_theta(problem)
    crb = I.cramer_rao(problem, truth)
    res = I.fit_parametric(problem)
    assert abs(res.theta["peak_temperature_k"] - 800.0) < 2.0
    assert abs(res.theta["emissivity"] - 0.5) < 0.01 and abs(res.theta["sigma_m"] - 0.2) < 0.002
    assert res.sigma["peak_temperature_k"] == pytest.approx(crb["peak_temperature_k"], rel=0.1)
    peaks = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for s in range(20):
            peaks.append(I.fit_parametric(problem.redraw(100 + 2 * s)).theta["peak_temperature_k"])
    ratio = np.std(peaks, ddof=1) / res.sigma["peak_temperature_k"]
    assert 0.65 < ratio < 1.4, (ratio, peaks)
    assert abs(np.mean(peaks) - 800.0) < 2.0
    # what the 20 draws' mean keeps beyond the camera noise (its sigma / sqrt(20)) is the one render's Monte Carlo
    # noise (measured: the render's emission_variance through the fit) and the quadrature (a refinement's move)
    _, _, quad = I.converge_quadrature(problem, res)
    u = I.stated_uncertainty(problem, res, quad)["terms"]
    other = np.hypot(u["render_monte_carlo"]["peak_temperature_k"], u["quadrature"]["peak_temperature_k"])
    bias = np.mean(peaks) - 800.0
    assert abs(bias) <= 2 * np.hypot(other, res.sigma["peak_temperature_k"] / np.sqrt(20)), (bias, u)
    assert 0 < u["render_monte_carlo"]["peak_temperature_k"] < 2.0, u


@pytest.mark.slow
def test_real_arrays_after_nuc_their_stated_sigma_is_the_scatter_over_arrays(renders):
    """The 14-bit presets' arrays (PRNU, offsets, a spread non-linearity, defects, 14-bit codes) through their NUC
    and radiometric calibration: over 12 arrays of each make (fixed-pattern seeds) and noise draws, the peak's
    scatter agrees with the stated Fisher 1-sigma, whose pixel variances carry the residual fixed pattern and the
    quantisation (chi-square interval of a 12-sample standard deviation: 0.58 .. 1.5), the mean within 2 K of
    800 K; without those variances the same frames' 1-sigma is 10 % smaller (the temporal noise alone)."""
    from mitsuba_ir.config.readout import preset

    readouts = (preset("mwir_insb_14bit"), preset("lwir_mct_14bit"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        P = I.TwoBandProblem.from_images(renders["mwir"], renders["lwir"], TAU, seed=0, readouts=readouts)
        assert all(b.radiometric is not None for b in P.bands) and all((~b.mask).any() for b in P.bands)
        fit0 = I.fit_parametric(P)
        peaks, sig, sig_temporal = [], [], []
        for k in range(12):
            Q = P if k == 0 else P.redraw(200 + 2 * k, fpn_seed_offset=k)
            f = I.fit_parametric(Q, x0=fit0.x)
            peaks.append(f.theta["peak_temperature_k"])
            sig.append(f.sigma["peak_temperature_k"])
            for b in Q.bands:  # the temporal noise alone
                b.var = b.op.model.noise(np.maximum(b.data, 0.0))["total"] ** 2
            sig_temporal.append(I.fit_parametric(Q, x0=f.x).sigma["peak_temperature_k"])
    ratio = np.std(peaks, ddof=1) / np.mean(sig)
    assert 0.58 < ratio < 1.5, (ratio, peaks, sig)
    assert abs(np.mean(peaks) - 800.0) < 2.0
    assert np.mean(sig_temporal) < 0.95 * np.mean(sig)  # what the conversion leaves: +11 % on the 1-sigma here
    u = I.stated_uncertainty(P, fit0)["terms"]
    assert 0 < u["calibration"]["peak_temperature_k"] < 0.5 * u["camera_noise"]["peak_temperature_k"], u


def test_the_thesis_estimator_on_real_arrays_after_nuc_sees_what_the_ideal_arrays_see(renders):
    """The thesis' two-band estimator on the 14-bit presets' codes (raw codes through the NUC in floating point,
    back to electrons by the radiometric calibration): along the axis it differs from the ideal arrays' estimate on
    the same seed by noise only -- a mean difference within 3 standard errors of 0, an rms like that between two
    noise draws of the ideal arrays (measured 3.9 vs 3.6 K at 0.125 ms; the conversion's own variance the rest)."""
    from mitsuba_ir.analysis.retrieval import retrieve

    presets = ("mwir_insb_14bit", "lwir_mct_14bit")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ideal, other = (retrieve(renders["mwir"], renders["lwir"], TAU, seed=s) for s in (0, 10))
        real = retrieve(renders["mwir"], renders["lwir"], TAU, seed=0, presets=presets)
    assert real.summary["cameras"] == ",".join(presets) and ideal.summary["cameras"] == "ideal"
    ok = np.isfinite(ideal.t_eff_k) & np.isfinite(real.t_eff_k) & np.isfinite(other.t_eff_k)
    assert ok.sum() > 20
    d, d0 = (real.t_eff_k - ideal.t_eff_k)[ok], (other.t_eff_k - ideal.t_eff_k)[ok]
    rms, rms0 = float(np.sqrt(np.mean(d**2))), float(np.sqrt(np.mean(d0**2)))
    assert abs(float(d.mean())) < 3 * rms / np.sqrt(d.size), (d.mean(), rms)
    assert 0.7 < rms / rms0 < 1.5, (rms, rms0)
    # what the estimator is given, per band and pixel: the converted frame less the camera's noise-free signal, in
    # units of its stated noise (temporal + what the conversion leaves), over every usable pixel: unbiased to 0.02
    # sigma, unit spread (a 1 % gain error in one band, below what one noisy estimate resolves, is 0.06 sigma here)
    from mitsuba_ir.analysis.retrieval import _band_frame

    for band, det, name in (("mwir", "insb", presets[0]), ("lwir", "hgcdte", presets[1])):
        cam, f, bad, _, conv = _band_frame(renders[band], det, TAU, 0, None, name)
        dark = cam.header.dark_current_e_s * TAU
        var = cam.noise["total"] ** 2 + conv.radiometric.variance_e2(cam.signal_e)
        z = ((f - dark - cam.signal_e) / np.sqrt(var))[~bad]
        assert z.size > 0.99 * f.size and abs(float(z.mean())) < 0.02 and 0.9 < float(z.std()) < 1.1, (band, z.mean(),
                                                                                                     z.std())
        assert cam.fixed_pattern.defective.any() and bad[cam.fixed_pattern.defective].all()  # never a dead/hot one


@pytest.mark.slow
def test_inverse_jacobian_matches_finite_differences(problem):
    """The analytic Jacobian of the texel model (texel -> geometry -> camera -> whitened misfit) against central
    differences of the misfit, for texels at the spot, on its flank and off it, the rest of the body and eps;
    and the texel linear map against the per-hit forward path (op after pixel means) for a texel field."""
    grid = I.texel_grid(problem, z_range=(-0.6, 0.6))  # the spot and its surroundings (1600 texels cost 8x)
    ops = I.texel_operator(problem, grid)
    truth = I.texel_truth(problem, grid, I.truth_theta(problem))
    # the texel map against the per-hit path: hits take their texel's temperature
    for b, op in zip(problem.bands, ops):
        bp = b.geometry.planck
        t_hit = np.where(op.index >= 0, truth[np.maximum(op.index, 0)], 333.0)
        direct = b.op(b.geometry.emission(t_hit)).ravel()
        via = op.apply(bp(truth)) + op.rest.T @ bp(np.array([333.0]))[:, 0]
        np.testing.assert_allclose(via, direct, rtol=1e-6, atol=1e-6 * np.abs(direct).max())
    base = I.fit_inverse(problem, grid=grid, ops=ops, start=(truth, 300.0, 0.5), max_iter=0, jacobian=True)
    r0, J = base.residuals, base.jacobian
    n = len(grid.keys)
    z = np.argsort(np.abs(grid.z_c) + 10 * np.abs(grid.phi_c))
    picks = [int(z[0]), int(z[40]), int(z[-1]), n, n + 1]
    for j in picks:
        h = 1e-5 if j < n + 1 else 1e-6
        x = [np.log(truth).copy(), np.log(300.0), 0.5]
        xp = [x[0].copy(), x[1], x[2]]
        xm = [x[0].copy(), x[1], x[2]]
        if j < n:
            xp[0][j] += h
            xm[0][j] -= h
        elif j == n:
            xp[1] += h
            xm[1] -= h
        else:
            xp[2] += h
            xm[2] -= h
        rp = I.fit_inverse(problem, grid=grid, ops=ops, start=(np.exp(xp[0]), np.exp(xp[1]), xp[2]), max_iter=0,
                           jacobian=True).residuals
        rm = I.fit_inverse(problem, grid=grid, ops=ops, start=(np.exp(xm[0]), np.exp(xm[1]), xm[2]), max_iter=0,
                           jacobian=True).residuals
        fd = (rp - rm) / (2 * h)
        # rtol 5e-4: the Jacobian is the exact slope of the 1/T table's linear piece; a difference that straddles a
        # node averages two pieces, whose slopes differ by up to 2.5e-4 in the LWIR (ln B is less linear in 1/T there)
        np.testing.assert_allclose(J[:, j], fd, rtol=5e-4, atol=1e-6 * np.abs(fd).max() + 1e-9)
    assert r0.shape[0] == J.shape[0]
    # the normal equations the fit assembles (per band J_u^T J_u of the texel modes, the cross terms, the sparse
    # prior) against J^T J of the whole Jacobian: the posterior sigmas and the evidence agree
    st = (truth * 1.05, 310.0, 0.48)
    fit = I.fit_inverse(problem, grid=grid, ops=ops, start=st, max_iter=0, jacobian=True)
    H = fit.jacobian.T @ fit.jacobian
    cov = np.linalg.inv(H)
    np.testing.assert_allclose(fit.sigma_texel_k, fit.t_texel_k * np.sqrt(np.diag(cov)[:n]), rtol=1e-7)
    assert fit.sigma_emissivity == pytest.approx(np.sqrt(cov[n + 1, n + 1]), rel=1e-7)
    logdet = np.linalg.slogdet(H)[1]
    pr = TX._prior_rank(n, *TX._neighbour_pairs(grid))
    expect = -0.5 * fit.chi2 - 0.5 * logdet + np.sum(np.log(fit.t_texel_k)) - pr * np.log(fit.smoothness_k)
    assert fit.log_evidence == pytest.approx(expect, abs=1e-6)


@pytest.mark.slow
def test_inverse_meets_the_target(problem):
    """Non-parametric field from a data-driven start: peak within 10 K of 800 K, RMS along the axis (against the
    point truth) <= 15 K, eps within 0.02; the thesis' estimator on the same frames is off by > 100 K RMS."""
    res = I.run(problem.bands[0].image, problem.bands[1].image, "inverse", TAU, seed=0, smoothness_k=20.0)  # (the
    # evidence's choice, the default, costs ~9 fits here: the sequence tests check it on a smaller grid)
    s = res.summary
    assert abs(s["peak_temperature_k"] - 800.0) < 10.0
    assert s["rms_error_along_axis_k"] <= 15.0
    assert abs(s["emissivity"] - 0.5) < 0.02
    assert s["thesis_rms_error_along_axis_k"] > 100.0
    assert 0 < s["peak_temperature_uncertainty_k"] < 30.0


@pytest.mark.slow
def test_deconvolution_baseline_inverts_its_psf_and_still_fails_on_the_spot(problem):
    """The Wiener step inverts its own FPA-level PSF where it can (the restoration re-blurred is the data to 5e-3 of the peak;
    a blurred single pixel does not come back whole: MTF_turb at r0 = 0.25 m leaves |H|^2 < 1e-10 at high
    frequencies, 79 % (MWIR) and 31 % (LWIR) of the pixel come back); yet
    the thesis' fit after deconvolution still overshoots the 800 K spot by > 150 K on noise-free data (the PSF is
    undersampled at the FPA and differs between the bands: what the model-based methods fix)."""
    import copy

    Q = copy.copy(problem)
    Q.bands = [copy.copy(b) for b in problem.bands]
    q = np.unravel_index(int(np.argmax(np.where(problem.bands[0].mask, problem.bands[0].data, -np.inf))),
                         problem.bands[0].data.shape)
    for b in Q.bands:
        psf = I.fpa_psf(b, q)
        assert psf.sum() == pytest.approx(1.0) and psf[q] == psf.max()
        b.data = b.op.s_bg + 1e6 * psf
    rec = I.fit_deconvolve(Q, nsr=1e-10).restored
    for x, b in zip(rec, Q.bands):  # re-blurred, the restoration is the data (Wiener with a vanishing NSR)
        psf = I.fpa_psf(b, q)
        shape = tuple(2 * n for n in psf.shape)
        k = np.zeros(shape)
        k[:psf.shape[0], :psf.shape[1]] = psf
        k = np.roll(k, (-int(q[0]), -int(q[1])), axis=(0, 1))
        xx = np.zeros(shape)
        xx[:psf.shape[0], :psf.shape[1]] = x - b.op.s_bg
        re = np.fft.irfft2(np.fft.rfft2(xx) * np.fft.rfft2(k), s=shape)[:psf.shape[0], :psf.shape[1]]
        np.testing.assert_allclose(re, 1e6 * psf, atol=5e-3 * 1e6 * psf.max())
        # but the pixel itself does not come back: turbulence leaves |H|^2 < 1e-10 at high frequencies
        assert (x - b.op.s_bg)[q] < 0.9e6
    for b in Q.bands:
        b.data = b.signal_true
    t = I.fit_deconvolve(Q, nsr=1e-2).t_eff_k
    assert t[q] > 950.0


@pytest.mark.slow
def test_end_to_end_gradient_through_mitsuba_matches_finite_differences(problem):
    """temperature -> Mitsuba render (AD) -> camera operator (CustomOp, adjoint backward) -> misfit: the AD gradient
    w.r.t. the hot spot's peak, body temperature and width against central differences of the same seeded pipeline
    (1 %), and the camera operator's adjoint against its transpose identity <O x, y> = <x, O^T y>."""
    rng = np.random.default_rng(3)
    op = problem.bands[0].op
    x = rng.normal(size=(op.K, op.crop[3], op.crop[2]))
    y = rng.normal(size=op.shape)
    assert np.sum(op(x) * y) == pytest.approx(np.sum(x * op.adjoint(y)), rel=1e-10)
    v = {"peak_temperature": 790.0, "body_temperature": 302.0, "sigma": 0.21}
    _, g = I.ad_misfit(problem, v, spp=8)
    for name, h in (("peak_temperature", 0.5), ("body_temperature", 0.5), ("sigma", 2e-4)):
        vp, vm = dict(v), dict(v)
        vp[name] += h
        vm[name] -= h
        fd = (I.ad_misfit(problem, vp, spp=8, grad=False)[0] - I.ad_misfit(problem, vm, spp=8, grad=False)[0]) / (2 * h)
        assert g[name] == pytest.approx(fd, rel=0.01), (name, g[name], fd)


@pytest.mark.slow
def test_retrieve_cli_parametric_and_frames(renders, tmp_path):
    """`mitsuba-ir retrieve --method parametric` writes maps.exr, profile.csv, summary.json, profile.png with the peak
    within 2 K; camera EXRs passed as --frames give a fit too; bad options are one line, exit 2."""
    from tests._cli import EXE as exe
    d = renders["dir"]
    run = lambda *a: subprocess.run([str(exe), *map(str, a)], capture_output=True, text=True, timeout=300)  # noqa: E731
    p = run("retrieve", d / "mwir.exr", d / "lwir.exr", "-o", tmp_path / "p")
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert abs(s["peak_temperature_k"] - 800.0) < 2.0 and s["method_name"] == "parametric"
    assert s["crb_peak_temperature_k"] > 0 and s["thesis_rms_error_along_axis_k"] > 100
    # the stated 1-sigma is its five named terms in quadrature; the render's Monte Carlo term is measured; the ideal
    # arrays have no radiometric calibration to be wrong
    terms = s["uncertainty_terms_k"]
    assert set(terms) == {"camera_noise", "model_misfit", "render_monte_carlo", "quadrature", "calibration"}
    assert terms["calibration"] == 0.0 and s["cameras"] == "ideal"
    assert s["peak_temperature_uncertainty_k"] == pytest.approx(np.sqrt(sum(v * v for v in terms.values())), rel=1e-9)
    assert s["render_monte_carlo_measured"] and terms["render_monte_carlo"] > 0 and s["quadrature_converged"]
    import OpenEXR

    with OpenEXR.File(str(tmp_path / "p" / "maps.exr")) as f:
        t = np.asarray(f.channels()["T_K"].pixels)
    # pixel means (2 x 2 hits) of the 0.2 m spot on render pixels 3.3 cm across and 6.9 cm along the axis (61.6 deg
    # elevation) that meet at its centre: 300 K + 500 K x 0.981 = 790 K
    assert 785.0 < t.max() < 800.0 and np.all(np.isfinite(t))
    # the thesis' estimator on the real cameras' codes after their NUC (the same failing estimator: > 100 K off)
    p = run("retrieve", d / "mwir.exr", d / "lwir.exr", "--method", "thesis", "--presets",
            "mwir_insb_14bit,lwir_mct_14bit", "-o", tmp_path / "th")
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "th" / "summary.json").read_text())
    assert s["cameras"] == "mwir_insb_14bit,lwir_mct_14bit" and s["rms_error_along_axis_k"] > 100
    for band, det in (("mwir", "insb"), ("lwir", "hgcdte")):
        p = run("-q", "camera", d / f"{band}.exr", "--detector", det, "--integration-time", TAU,
                "-o", tmp_path / f"cam_{band}.exr")
        assert p.returncode == 0, p.stderr
    p = run("retrieve", d / "mwir.exr", d / "lwir.exr", "--frames", tmp_path / "cam_mwir.exr", tmp_path / "cam_lwir.exr",
            "-o", tmp_path / "f")
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "f" / "summary.json").read_text())
    assert abs(s["peak_temperature_k"] - 800.0) < 2.0 and s["noise"] == "given frames"
    # header values the retrieval relies on are read while the file is open and must agree (a 1 ms
    # frame retrieved at the default 0.125 ms gave 882.5 K, eps 1.000 for a true 800 K, exit 0)
    p = run("-q", "camera", d / "mwir.exr", "--integration-time", 1e-3, "-o", tmp_path / "cam_mwir_1ms.exr")
    assert p.returncode == 0, p.stderr  # (default detector of an MWIR render: insb)
    p = run("-q", "camera", d / "lwir.exr", "--integration-time", TAU, "-o", tmp_path / "cam_lwir_default.exr")
    assert p.returncode == 0, p.stderr
    with OpenEXR.File(str(tmp_path / "cam_lwir_default.exr")) as f:
        assert f.header()["mitsubaIR.detector"] == "hgcdte"  # the LWIR render's default detector
    p = run("camera", d / "lwir.exr", "--detector", "insb", "-o", tmp_path / "cam_lwir_insb.exr")
    assert p.returncode == 2 and "does not respond" in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not (tmp_path / "cam_lwir_insb.exr").exists()
    p = run("-q", "camera", d / "lwir.exr", "--detector", "insb", "--allow-band-mismatch", "--integration-time", TAU,
            "-o", tmp_path / "cam_lwir_insb.exr")
    assert p.returncode == 0, p.stderr
    for frames, msg in (((tmp_path / "cam_mwir_1ms.exr", tmp_path / "cam_lwir.exr"), "integration time 0.001 s"),
                        ((tmp_path / "cam_lwir.exr", tmp_path / "cam_mwir.exr"), "band"),
                        ((tmp_path / "cam_mwir.exr", tmp_path / "cam_lwir_insb.exr"), "detector 'insb'")):
        p = run("retrieve", d / "mwir.exr", d / "lwir.exr", "--frames", *frames, "-o", tmp_path / "bad")
        assert p.returncode == 2 and msg in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
        assert not (tmp_path / "bad").exists() or not any((tmp_path / "bad").iterdir())
    # the thesis estimator never writes NaN: at 10 s the peak pixel is at the full well (one line, exit 2, nothing
    # written; it once wrote NaN into summary.json and reported 50 K), at 1e-12 s the search stops at its bound
    # (said, in a warning line and summary.json; it once reported 5000 K silently)
    p = run("retrieve", d / "mwir.exr", d / "lwir.exr", "--method", "thesis", "--integration-time", 10,
            "-o", tmp_path / "t10")
    assert p.returncode == 2 and "full well" in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not (tmp_path / "t10").exists()
    p = run("retrieve", d / "mwir.exr", d / "lwir.exr", "--method", "thesis", "--integration-time", 1e-12,
            "-o", tmp_path / "t12")
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "t12" / "summary.json").read_text())  # (json.loads refuses nothing: check NaN)
    assert "NaN" not in (tmp_path / "t12" / "summary.json").read_text()
    assert s["peak_at_search_bound"] is True and s["pixels_at_search_bound"] >= 1
    assert s["peak_temperature_k"] in (50.0, 5000.0) or min(abs(s["peak_temperature_k"] - b) for b in (50, 5000)) < 0.01
    assert "bound of the search" in p.stderr
    p = run("retrieve", d / "mwir.exr", d / "lwir.exr", "--method", "thesis", "--integration-time", 3e-3,
            "-o", tmp_path / "t3")
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "t3" / "summary.json").read_text())
    assert "NaN" not in (tmp_path / "t3" / "summary.json").read_text()
    assert s["saturated_pixels_dropped"] == 0 and s["axis_pixels"] > 10 and s["peak_at_search_bound"] is False
    # the parametric fit drops the pixels at the full well and says how many, per band (at 10 ms the hot spot
    # collects up to 3.8e7 e- in MWIR, 5.6e7 e- in LWIR, against the 2e7 e- well)
    p = run("retrieve", d / "mwir.exr", d / "lwir.exr", "--integration-time", 1e-2, "-o", tmp_path / "p3")
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "p3" / "summary.json").read_text())
    assert s["saturated_pixels_dropped"]["mwir"] > 0 and s["saturated_pixels_dropped"]["lwir"] > 0
    for bad, msg in ((["--smoothness", "-1"], "--smoothness"), (["--method", "magic"], "--method"),
                     (["--frames", tmp_path / "cam_mwir.exr", tmp_path / "nosuch.exr"], "no such file")):
        p = run("retrieve", d / "mwir.exr", d / "lwir.exr", *bad, "-o", tmp_path / "x")
        assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and msg in p.stderr, p.stderr


@pytest.mark.slow
def test_retrieve_finds_a_users_scene_with_scenes_option(tmp_path):
    """A render of a user's copy of the scene (another file name) is retrieved with --scenes; without it, one line
    naming the option, exit 2."""
    from tests._cli import EXE as exe
    run = lambda *a: subprocess.run([str(exe), *map(str, a)], capture_output=True, text=True, timeout=300)  # noqa: E731
    assert run("scenes", "--copy-to", tmp_path / "s").returncode == 0
    xmls = []
    for band in ("mwir", "lwir"):
        src = tmp_path / "s" / f"detec_{band}.xml"
        dst = tmp_path / "s" / f"my_{band}.xml"
        dst.write_text(src.read_text())
        xmls.append(dst)
        p = run("-q", "render", dst, "-o", tmp_path / f"{band}.exr", "-D", "film_size=512", "--spp", "2", "--bins", "2")
        assert p.returncode == 0, p.stderr
    p = run("retrieve", tmp_path / "mwir.exr", tmp_path / "lwir.exr", "-o", tmp_path / "r")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "--scenes" in p.stderr, p.stderr
    # the scenes swapped: refused, naming the band (it once gave 1019.6 K for the 800 K spot, exit 0)
    p = run("retrieve", tmp_path / "mwir.exr", tmp_path / "lwir.exr", "--scenes", *xmls[::-1], "-o", tmp_path / "r")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "LWIR scene" in p.stderr, p.stderr
    assert not (tmp_path / "r").exists()
    p = run("retrieve", tmp_path / "mwir.exr", tmp_path / "lwir.exr", "--scenes", *xmls, "-o", tmp_path / "r")
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert abs(s["peak_temperature_k"] - 800.0) < 5.0


@pytest.mark.slow
def test_retrieve_cli_coverage(renders, tmp_path):
    """`mitsuba-ir retrieve --coverage 3` retrieves three seeded noisy frame pairs and writes coverage.json (the
    summary: draws, coverage fractions, mean |error| / sigma), coverage.csv (one row per draw, error / sigma the
    ratio of its columns) and coverage.png; the coverage needs a method with a stated sigma and simulated frames
    (one line, exit 2, nothing written)."""
    import csv

    from tests._cli import EXE as exe
    d = renders["dir"]
    run = lambda *a: subprocess.run([str(exe), *map(str, a)], capture_output=True, text=True, timeout=600)  # noqa: E731
    p = run("retrieve", d / "mwir.exr", d / "lwir.exr", "--coverage", 3, "--seed", 40, "-o", tmp_path / "c")
    assert p.returncode == 0, p.stderr
    assert "within 1 sigma" in p.stdout
    s = json.loads((tmp_path / "c" / "coverage.json").read_text())
    assert s["draws"] == 3 and s["method"] == "parametric" and s["truth_peak_k"] == 800.0
    assert 0.0 <= s["within_1_sigma"] <= s["within_2_sigma"] <= 1.0 and s["mean_stated_sigma_k"] > 0
    rows = list(csv.DictReader(open(tmp_path / "c" / "coverage.csv")))
    assert [int(r["seed"]) for r in rows] == [40, 42, 44]
    for r in rows:
        assert float(r["error_over_sigma"]) == pytest.approx(float(r["error_k"]) / float(r["stated_sigma_k"]))
    z = np.array([float(r["error_over_sigma"]) for r in rows])
    assert s["mean_abs_error_over_sigma"] == pytest.approx(np.mean(np.abs(z)))
    assert (tmp_path / "c" / "coverage.png").stat().st_size > 1000
    for extra, msg in ((("--method", "thesis"), "--method must be one of"),
                       (("--frames", d / "mwir.exr", d / "lwir.exr"), "not with --frames")):
        p = run("retrieve", d / "mwir.exr", d / "lwir.exr", "--coverage", 3, *extra, "-o", tmp_path / "bad")
        assert p.returncode == 2 and msg in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
        assert not (tmp_path / "bad").exists() or not any((tmp_path / "bad").iterdir())


@pytest.mark.slow
def test_render_noise_term_is_the_propagated_pixel_variance(problem):
    """The render's Monte Carlo term (exact, through the camera operator's adjoint) against an independent
    propagation: 300 draws of the emission layer's noise (N(0, emission_variance) per pixel and bin) pushed forward
    through the camera and the fit's linear response; their scatter equals the stated term within 12 % (the 300-draw
    standard deviation's spread is 4 %), for the peak and the emissivity."""
    from mitsuba_ir.analysis.forward import crop_of

    fit = I.fit_parametric(problem)
    exact = I.render_noise_sigma(problem, fit)
    A = fit.cov @ fit.jac.T
    rng = np.random.default_rng(5)
    draws = []
    for _ in range(300):
        r = []
        for b in problem.bands:
            sd = np.sqrt(crop_of(b.image, b.image.layers["emission_variance"]).astype(float))
            r.append((b.op(sd * rng.standard_normal(sd.shape)) / np.sqrt(b.var))[b.mask])
        draws.append(-A @ np.concatenate(r))
    mc = np.std(np.array(draws), axis=0)
    for i in (0, 5):
        assert mc[i] == pytest.approx(exact[i], rel=0.12), (i, mc[i], exact[i])


def test_texel_modes_gather_the_operator_and_state_their_truncation(problem):
    """The texel map in spectral modes (a dense (K, q, n) map and its Gram blocks were 17 GB on the
    default renders): the phase-grouped gather of a kernel equals CameraOperator.point_matrix (an independent index
    computation) to 1e-12; the modes kept are the fewest that meet the tolerance on the probe fields, and on fields
    they were not chosen on (another seed's random texels, the true spot) the truncation error stays within twice
    the stated one, at a loose tolerance (fewer modes than bins) as at the default."""
    from mitsuba_ir.analysis.inversion import texel_modes as TM

    b = problem.bands[0]
    op, g = b.op, b.geometry
    rng = np.random.default_rng(5)
    pix = np.unique(rng.choice(g.pixel, 300))
    w = g.crop[2]
    ph = TM.PixelPhases(op, pix // w, pix % w)
    for k in (0, op.K - 1):
        cols = np.empty((len(pix), op.shape[0] * op.shape[1]))
        for s0, s1, blk in ph.blocks(op.hbox[k] * op.c[k], chunk=37):
            cols[ph.order[s0:s1]] = blk
        ref = op.point_matrix(k, pix // w, pix % w).T
        np.testing.assert_allclose(cols, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    grid = I.texel_grid(problem, z_range=(-0.6, 0.6))
    idx = I.texel_index(problem, grid, g)
    n = len(grid.keys)
    truth = I.texel_truth(problem, grid, I.truth_theta(problem))
    fields = [truth] + [np.exp(rng.uniform(np.log(250.0), np.log(2500.0), n)) for _ in range(3)]
    sigma = np.sqrt(b.var.ravel())
    for tol in (0.05, TM.MODE_TOLERANCE_SIGMA):
        top = TM.band_operator(b, idx, n, tol_sigma=tol)
        assert top.error_sigma <= tol and all(m.dtype == np.float32 for m in top.modes)
        if tol > 1e-2:
            assert top.n_modes < op.K  # a real truncation
            fewer = TM.TexelOperator(top.modes[:-1], top.basis[:, :-1], top.rest, idx, np.nan)
        for t in fields:
            t_hit = np.where(idx >= 0, t[np.maximum(idx, 0)], 300.0)
            exact = op(g.emission(t_hit)).ravel() - top.rest.T @ g.planck(np.array([300.0]))[:, 0]
            noise = np.sqrt(sigma ** 2 + np.abs(op(g.emission(t_hit)).ravel()))
            assert np.max(np.abs(top.apply(g.planck(t)) - exact) / noise) <= 2 * tol
        if tol > 1e-2:  # one mode fewer misses the tolerance on the probes: the count is the fewest
            probes = TM._probe_fields(g, idx, n, 0)
            worst = max(np.max(np.abs(fewer.apply(g.planck(t)) - (op(g.emission(th)).ravel()
                                                                  - top.rest.T @ g.planck(np.array([300.0]))[:, 0]))
                               / np.sqrt(sigma ** 2 + np.abs(op(g.emission(th)).ravel())))
                        for t, th in zip(probes["texel"], probes["hit"]))
            assert worst > tol


def test_the_iterations_normal_equations_from_the_mode_grams(problem):
    """The Levenberg-Marquardt iterations' normal equations (J_u^T J_u from the leading modes' Grams, no q n^2
    product per iteration) against the exact ones the posterior uses, at the data-driven start on the reduced
    renders: the gradient and the cross terms equal (1e-9: the optimum is the exact misfit's), the texel block
    within 1e-3 of its Frobenius norm (4e-4 MWIR / 3e-5 LWIR measured on the whole grid)."""
    grid = I.texel_grid(problem, z_range=(-0.6, 0.6))
    ops = I.texel_operator(problem, grid)
    n = len(grid.keys)
    t, tr, eps = TX.data_start(problem, grid)
    mis = TX._TexelMisfit(problem, ops, n, *TX._neighbour_pairs(grid), 60.0)
    _, H_exact, g_exact, _ = mis(np.log(t), np.log(tr), eps, True)
    mis.approximate = True
    _, H_gram, g_gram, _ = mis(np.log(t), np.log(tr), eps, True)
    np.testing.assert_allclose(g_gram, g_exact, rtol=1e-9, atol=1e-9 * np.abs(g_exact).max())
    np.testing.assert_allclose(H_gram[:, n:], H_exact[:, n:], rtol=1e-9, atol=1e-9 * np.abs(H_exact[:, n:]).max())
    rel = np.linalg.norm(H_gram[:n, :n] - H_exact[:n, :n]) / np.linalg.norm(H_exact[:n, :n])
    assert rel < 1e-3
