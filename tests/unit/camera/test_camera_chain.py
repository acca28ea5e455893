"""The camera: MTFs, FFT op gradients, QE, noise terms against hand values, FPA pipeline properties."""
import math

import numpy as np
import pytest
from scipy import constants as C

from mitsuba_ir.camera import mtf as M
from mitsuba_ir.camera import noise as N
from mitsuba_ir.camera.detectors import HC_EV_M, detector, hgcdte_bandgap_ev, hgcdte_x_for_cutoff
from mitsuba_ir.camera.fftconv import apply_mtf
from mitsuba_ir.camera.pipeline import Optics, fpa_signal


# --------------------------------------------------------------------------- MTF
def test_annular_closed_form_vs_pupil_autocorrelation():
    lam, F, eps = 4e-6, 10.0, 1 / 3
    nu, num = M.optical_mtf_numerical(lam, F, eps, d_samples=160, q=2)
    ref = M.optical_mtf(nu, lam, F, eps)
    assert np.max(np.abs(num - ref)) < 1e-3
    # without the Richardson step the pixelated pupil is visibly off (the check has teeth)
    _, raw = M.optical_mtf_numerical(lam, F, eps, d_samples=160, q=2, richardson=False)
    assert np.max(np.abs(raw - ref)) > 2e-3


def test_optical_mtf_limits_and_cutoff():
    lam, F = 3.4e-6, 10.0
    nu_c = 1 / (lam * F)
    assert M.optical_mtf(0.0, lam, F, 1 / 3) == pytest.approx(1.0)
    assert M.optical_mtf(nu_c * 0.999, lam, F, 1 / 3) < 1e-3
    assert M.optical_mtf(nu_c * 1.001, lam, F, 1 / 3) == 0.0
    # clear aperture at nu_c / 2: (2/pi)(acos(1/2) - (1/2) sqrt(3/4))
    assert M.optical_mtf(nu_c / 2, lam, F, 0.0) == pytest.approx(2 / math.pi * (math.acos(0.5) - 0.5 * math.sqrt(0.75)))
    # the obscuration lowers mid frequencies and raises high ones relative to a clear pupil
    assert M.optical_mtf(0.3 * nu_c, lam, F, 1 / 3) < M.optical_mtf(0.3 * nu_c, lam, F, 0.0)
    assert M.optical_mtf(0.8 * nu_c, lam, F, 1 / 3) > M.optical_mtf(0.8 * nu_c, lam, F, 0.0)


def test_detector_mtf_zero_at_inverse_width_and_sampling_equal():
    w = 25e-6
    assert M.detector_mtf(1 / w, 0.0, w) == pytest.approx(0.0, abs=1e-15)
    assert M.detector_mtf(0.5 / w, 0.0, w) == pytest.approx(2 / math.pi)
    f = np.linspace(0, 1e5, 7)
    assert np.allclose(M.sampling_mtf(f, f[::-1], w), M.detector_mtf(f, f[::-1], w))


def test_turbulence_mtf_fried_and_r0_scaling():
    lam, f, r0 = 4e-6, 6.0, 0.25
    nu = 2 * r0 / (lam * f)  # lambda f nu / r0 = 2: the 5/3 exponent matters here (at 1 any exponent fits)
    assert M.turbulence_mtf(nu, lam, f, r0) == pytest.approx(math.exp(-3.44 * 2 ** (5 / 3)), rel=1e-12)
    # r0 given at 0.5 um scales as lambda^(6/5): at 4 um r0 is 8^1.2 larger
    scaled = M.turbulence_mtf(nu, lam, f, r0, r0_wavelength_m=0.5e-6)
    assert scaled == pytest.approx(math.exp(-3.44 * (2 * 8 ** -1.2) ** (5 / 3)), rel=1e-12)
    assert M.turbulence_mtf(nu, lam, f, r0, short_exposure=True, aperture_m=0.6) > M.turbulence_mtf(nu, lam, f, r0)
    assert M.jitter_mtf(1e4, 1e-5) == pytest.approx(math.exp(-2 * math.pi**2 * 1e-10 * 1e8))


def test_psf_energy_conservation_and_no_wraparound():
    rng = np.random.default_rng(3)
    img = np.zeros((2, 64, 64))
    img[:, 30:34, 20:44] = rng.random((2, 4, 24))
    img[:, 0:2, 0:2] = 5.0  # energy at the border must not wrap to the other side
    mtf = lambda k, fx, fy: M.optical_mtf(np.hypot(fx, fy), 4e-6 * (k + 1), 10.0, 1 / 3)  # noqa: E731
    full = apply_mtf(img, mtf, 5e-6, keep_padding=True)
    assert np.allclose(full.sum(axis=(1, 2)), img.sum(axis=(1, 2)), rtol=1e-9)  # MTF(0) = 1: energy kept
    out = apply_mtf(img, mtf, 5e-6)
    assert np.allclose(out, full[:, :64, :64])
    # no wrap-around: the far corner stays dark, while an unpadded circular convolution lights it
    fx, fy = np.meshgrid(np.fft.fftfreq(64, 5e-6), np.fft.fftfreq(64, 5e-6), indexing="xy")
    circ = np.real(np.fft.ifft2(np.fft.fft2(img[0]) * mtf(0, fx, fy)))
    assert circ[-1, -1] > 0.02 * 5.0
    assert abs(out[0, -1, -1]) < 0.1 * circ[-1, -1]


def test_mtf_op_gradient_matches_finite_differences(mi_spectral):
    import drjit as dr
    from drjit.llvm.ad import TensorXf

    rng = np.random.default_rng(1)
    x0 = rng.random((1, 24, 24)).astype(np.float32)
    wts = rng.random((1, 24, 24)).astype(np.float32)
    mtf = lambda k, fx, fy: M.optical_mtf(np.hypot(fx, fy), 4e-6, 10.0, 1 / 3)  # noqa: E731

    def loss_np(x):
        return float((apply_mtf(x.astype(np.float64), mtf, 10e-6) * wts).sum())

    x = TensorXf(x0)
    dr.enable_grad(x)
    y = apply_mtf(x, mtf, 10e-6)
    loss = dr.sum((y * TensorXf(wts)).array)
    dr.backward(loss)
    g = np.asarray(dr.grad(x))
    h = 1e-2
    for (i, j) in [(3, 4), (12, 12), (20, 1)]:
        xp, xm = x0.copy(), x0.copy()
        xp[0, i, j] += h
        xm[0, i, j] -= h
        fd = (loss_np(xp) - loss_np(xm)) / (2 * h)
        assert g[0, i, j] == pytest.approx(fd, rel=2e-3, abs=1e-5)


# --------------------------------------------------------------------------- QE and bandgaps
def test_quantum_efficiency_cutoffs_and_bounds():
    insb = detector("insb")
    assert 5.3e-6 <= insb.cutoff_m() <= 5.5e-6
    assert insb.cutoff_m(300.0) == pytest.approx(7.1e-6, rel=0.02)  # Table 4.1: 7 um at 300 K
    mct = detector("hgcdte")
    assert mct.cutoff_m() == pytest.approx(13.78e-6, rel=1e-9)
    assert 0.20 <= mct.cd_fraction <= 0.21
    # HSC at the nominal x = 0.20, 77 K: Eg = 0.0830 eV (hand value), cutoff 14.9 um
    assert hgcdte_bandgap_ev(0.2, 77.0) == pytest.approx(-0.302 + 0.386 - 0.0324 + 0.006656 + 5.35e-4 * 77 * 0.6)
    assert HC_EV_M / hgcdte_bandgap_ev(0.2, 77.0) == pytest.approx(14.94e-6, rel=2e-3)
    assert hgcdte_x_for_cutoff(13.78e-6, 77.0) == pytest.approx(mct.cd_fraction)
    lam = np.linspace(2e-6, 20e-6, 500)
    for d in (insb, mct):
        eta = d.quantum_efficiency(lam)
        R = ((d.refractive_index - 1) / (d.refractive_index + 1)) ** 2
        assert np.all((eta >= 0) & (eta < 1 - R + 1e-12))
        assert np.all(np.diff(eta[lam > d.cutoff_m()]) <= 1e-12)  # falls beyond the cutoff
    assert insb.quantum_efficiency(4e-6) > 0.6 and insb.quantum_efficiency(6.5e-6) < 0.01
    assert mct.quantum_efficiency(10e-6) > 0.6 and mct.quantum_efficiency(20e-6) < 0.01  # Urbach tail: soft edge


def test_insb_absorption_is_eq_336_337():
    d = detector("insb")
    eg = float(d.bandgap_ev())
    E = eg + 0.04
    lam = HC_EV_M / E
    assert d.absorption_per_m(lam) == pytest.approx(1.9e6 * math.sqrt(0.04) + 8e4)
    lam_b = HC_EV_M / (eg - 0.01)
    assert d.absorption_per_m(lam_b) == pytest.approx(8e4 * math.exp(-0.01 / (C.k / C.e * 77.0)))


def test_bad_detector_names_the_problem():
    with pytest.raises(ValueError, match="detector must be one of"):
        detector("germanium")


# --------------------------------------------------------------------------- noise, hand values
def test_noise_terms_against_hand_calculations():
    area = (25e-6) ** 2
    # Johnson, HgCdTe (hand values: 2077 e- at 0.125 ms, 5875 e- at 1 ms)
    assert N.johnson_noise(77, 0.125e-3, 1.5e-3, area) == pytest.approx(2077, abs=1)
    assert N.johnson_noise(77, 1e-3, 1.5e-3, area) == pytest.approx(5875, abs=1)
    # InSb Johnson: sqrt(2 k 77 1e-3 / (q^2 1e3/area)) = 7.19
    assert N.johnson_noise(77, 1e-3, 1e3, area) == pytest.approx(7.195, abs=2e-3)
    # fat zero sqrt(k 77 1e-14)/q = 20.35; kTC with 1e-13: 64.35; preamp (1e-13/q) sqrt(4 k 77 / (3 5e-4 1e-3))
    assert N.fat_zero_noise(77, 1e-14) == pytest.approx(20.35, abs=0.01)
    assert N.ktc_noise(77, 1e-13) == pytest.approx(64.35, abs=0.01)
    assert N.preamp_noise(77, 1e-3, 1e-13, 5e-4) == pytest.approx(1e-13 / C.e * math.sqrt(4 * C.k * 77 / 1.5e-6))
    assert N.preamp_noise(77, 1e-3) == pytest.approx(0.0332, abs=1e-4)
    # transfer: sqrt(2 1e-5 256 1e6) = 71.55
    assert N.transfer_noise(1e6, 0.99999, 256) == pytest.approx(71.554, abs=1e-3)
    assert N.photon_noise(1e6) == pytest.approx(1000.0)
    assert N.noise_bandwidth_hz(1e-3) == pytest.approx(500.0)


def test_dark_current_reproduces_the_figure_of_merit_at_ambient():
    # at T_opr = T_amb the Janesick form returns D_FM A_d / q exactly (consistency of eqs. 3.40-3.41)
    d = detector("insb")
    area = (25e-6) ** 2
    c = N.dark_current_constant(5e-7, area, 300.0, float(d.bandgap_ev(300.0)))
    assert N.dark_current_e_per_s(c, 300.0, float(d.bandgap_ev(300.0))) == pytest.approx(5e-7 * area / C.e)
    # and falls by many orders of magnitude on cooling to 77 K
    assert N.dark_current_e_per_s(c, 77.0, float(d.bandgap_ev(77.0))) < 1e-6 * 5e-7 * area / C.e


def test_total_noise_by_hand():
    """HgCdTe, 1 ms, S = 1e4 and 1e6 e-: each variance from its printed equation with Table 4.1's
    numbers, written out here (eqs. 3.39, 3.43-3.47); the dark term is < 0.1 e- (Table 4.15: 0.09)."""
    kT, q, tau = C.k * 77.0, C.e, 1e-3
    for S in (1e4, 1e6):
        var = (S + 2 * (1 - 0.99999) * 256 * S + 2 * kT * tau / (q**2 * (1.5e-3 / (25e-6) ** 2))
               + kT * 1e-14 / q**2 + kT * 1e-13 / q**2 + (1e-13 / q) ** 2 * 4 * kT / (3 * 5e-4 * tau))
        total = float(N.noise_terms(S, tau, detector("hgcdte"))["total"])
        assert total == pytest.approx(math.sqrt(var), rel=1e-8, abs=0.01)
    assert math.sqrt(var) == pytest.approx(math.sqrt(1e6 + 5120 + 5875.0**2 + 20.35**2 + 64.35**2), rel=1e-4)


# --------------------------------------------------------------------------- FPA pipeline
def _uniform_stack(K=2, n=64, value=1e-3):
    return np.full((K, n, n), value, np.float32)


def test_uniform_scene_gives_the_closed_form_signal(mi_spectral):
    """A uniform radiance field: MTFs leave it unchanged, so each FPA pixel collects
    tau_opt tau_f (A_eff/s^2) L w^2 (lambda/hc) eta dlambda tau summed over bins."""
    lam = np.array([3.6e-6, 4.0e-6])
    dl = np.array([200.0, 200.0])
    det = detector("insb")
    L = 2e-3  # W/(m^2 sr nm)
    opt = Optics()
    s_img = 6.0 * 15794 / (15794 - 6.0)
    sig, _ = fpa_signal(_uniform_stack(value=L), lam, dl, 25e-6 / 4, 4, det, 1e-3, opt, s_img)
    S = np.asarray(sig)
    exp = sum(0.95 * opt.a_eff_m2 / s_img**2 * L * (25e-6) ** 2 * lk / (C.h * C.c) * det.quantum_efficiency(lk) * d * 1e-3
              for lk, d in zip(lam, dl))
    assert S.shape == (16, 16)
    assert np.allclose(S, exp, rtol=1e-5)


def test_alignment_and_energy_of_a_point_source(mi_spectral):
    """All the energy of a point source lands on the FPA (blur conserves it); det_center puts a
    source at the image centre into one pixel's middle, edge_center on a pixel corner."""
    lam = np.array([4e-6])
    det = detector("insb")
    img = np.full((1, 128, 128), 1e-6, np.float32)
    img[0, 63:65, 63:65] = 1.0  # 2x2 render pixels at the centre (os = 4)
    opt = Optics(turbulence="none")
    out = {}
    for al in ("edge_center", "det_center"):
        sig, _ = fpa_signal(img, lam, [100.0], 25e-6 / 4, 4, det, 1e-3, opt, 6.0, alignment=al)
        out[al] = np.asarray(sig)
    a, b = out["edge_center"], out["det_center"]
    # edge_center: the four pixels around the corner share the source equally
    c = a[15:17, 15:17]
    assert np.allclose(c, c.mean(), rtol=1e-3)
    # det_center: one pixel gets more than any edge_center pixel
    assert b.max() > 1.5 * a.max()
    # energy: the sums agree (det_center loses one row and column of background pixels)
    assert a.sum() == pytest.approx(b.sum() + (a.size - b.size) * a[0, 0], rel=1e-3)


def _uniform_image(L=2e-3, n=64, os_=4):
    """A rendered-looking uniform spectral image (radiance L W/(m^2 sr nm) in 2 bins)."""
    from mitsuba_ir.io.spectral_exr import SpectralImage

    lam = np.array([3.6e-6, 4.0e-6])
    attrs = {"mitsubaIR.oversampling": float(os_), "mitsubaIR.imagePlanePixel_m": 25e-6 / os_,
             "mitsubaIR.range_m": 15794.0, "mitsubaIR.binEdges_nm": [3400.0, 3800.0, 4200.0],
             "mitsubaIR.fpaPixelPitch_m": 25e-6, "mitsubaIR.pathRadianceSpace_W_m-2_sr-1_nm-1": [L, L]}
    return SpectralImage(lam, {"": np.full((2, n, n), L, np.float32)}, {"A": np.zeros((n, n), np.float32)}, attrs)


def test_photon_flux_and_snr_of_a_uniform_field_by_hand(mi_spectral):
    """Photon flux per FPA pixel = sum_k tau_f (A_eff/s^2) L_k w^2 (lambda_k / h c) dlambda_k (eq. 3.32, no QE),
    and SNR = S / sqrt(sum of the seven terms squared), each term from its printed equation by hand."""
    from mitsuba_ir.camera.pipeline import run_camera

    L, tau = 2e-3, 1e-3
    res = run_camera(_uniform_image(L), "insb", tau)
    opt = Optics()
    s_img = 6.0 * 15794 / (15794 - 6.0)
    lam, dl = np.array([3.6e-6, 4.0e-6]), np.array([400.0, 400.0])
    det = detector("insb")
    ph = sum(0.95 * opt.a_eff_m2 / s_img**2 * L * (25e-6) ** 2 * lk / (C.h * C.c) * d for lk, d in zip(lam, dl))
    assert np.allclose(res.photon_flux, ph, rtol=1e-5)
    S = tau * sum(0.95 * opt.a_eff_m2 / s_img**2 * L * (25e-6) ** 2 * lk / (C.h * C.c) * det.quantum_efficiency(lk) * d
                  for lk, d in zip(lam, dl))
    assert np.allclose(res.signal_e, S, rtol=1e-5)
    kT = C.k * 77.0
    terms = {"photon": S, "transfer": 2 * 1e-5 * 256 * S, "fat_zero": kT * 1e-14 / C.e**2, "ktc": kT * 1e-13 / C.e**2,
             "johnson": 2 * kT * tau / (C.e**2 * 1e3 / (25e-6) ** 2),
             "preamp": (1e-13 / C.e) ** 2 * 4 * kT / (3 * 5e-4 * tau)}
    dark = float(res.noise["dark"].flat[0]) ** 2  # (its own test: Table 4.15 in test_study_vs_thesis.py)
    snr = S / math.sqrt(sum(terms.values()) + dark)
    assert np.allclose(res.snr, snr, rtol=1e-5)
    assert not np.allclose(res.snr, S / math.sqrt(S), rtol=1e-3)  # total noise, not photon noise alone


def test_system_mtf_is_optics_times_fried_turbulence_once():
    from mitsuba_ir.camera.pipeline import system_mtf

    opt = Optics()
    lam, f = 4e-6, 6.0
    # the frequency where Fried's long-exposure factor is 1/2: (lam f nu / r0)^(5/3) = ln 2 / 3.44
    nu = (math.log(2) / 3.44) ** 0.6 * 0.25 / (lam * f)
    ref = M.optical_mtf(nu, lam, 10.0, 1 / 3) * 0.5
    assert system_mtf(lam, np.array([nu]), np.array([0.0]), opt)[0] == pytest.approx(ref, rel=1e-9)
    off = Optics(turbulence="none")
    assert system_mtf(lam, np.array([nu]), np.array([0.0]), off)[0] == pytest.approx(2 * ref, rel=1e-9)


def test_full_well_saturation_is_flagged_clipped_and_warned(mi_spectral, tmp_path):
    """Full well: the mean charge S + dark at tau = 1 s of the uniform field is ~1e3 x that at 1 ms (a hand
    value below); with the 2e7 e- default it saturates every pixel: flagged, the frame clipped to the well,
    a SaturationWarning naming the count; at 1 ms nothing saturates."""
    import dataclasses

    from mitsuba_ir.camera.model import SaturationWarning
    from mitsuba_ir.camera.pipeline import run_camera
    from mitsuba_ir.config.scenario import DEFAULT
    from mitsuba_ir.io.camera_exr import write_camera_exr

    img = _uniform_image(2e-3)
    ok = run_camera(img, "insb", 1e-3)
    assert ok.header.saturated_pixels == 0 and not ok.saturated.any()
    S_1ms = float(ok.signal_e.flat[0])
    assert S_1ms * 1e3 > DEFAULT.full_well_e  # hence saturation at 1 s
    with pytest.warns(SaturationWarning, match=f"{ok.signal_e.size} of {ok.signal_e.size} FPA pixels saturate"):
        sat = run_camera(img, "insb", 1.0)
    assert sat.saturated.all() and sat.header.saturated_pixels == sat.signal_e.size
    assert np.max(sat.frame) == DEFAULT.full_well_e
    # a larger well: no saturation, the frame keeps its Poisson spread
    big = run_camera(img, "insb", 1.0, scenario=dataclasses.replace(DEFAULT, full_well_e=1e12))
    assert not big.saturated.any() and np.std(big.frame) > 0.5 * math.sqrt(S_1ms * 1e3)
    with pytest.raises(ValueError, match="full well must be finite"):
        run_camera(img, "insb", 1e-3, scenario=dataclasses.replace(DEFAULT, full_well_e=float("nan")))
    # the flag travels to the EXR
    import OpenEXR

    write_camera_exr(sat, tmp_path / "c.exr")
    with OpenEXR.File(str(tmp_path / "c.exr")) as f:
        assert np.all(f.channels()["saturated"].pixels == 1.0)
        assert float(f.header()["mitsubaIR.full_well_e"]) == DEFAULT.full_well_e


def test_noise_terms_follow_every_scenario_parameter():
    """noise_terms reads C_I, C_S, g_m, CTE, N_pixel, pitch and T_amb from the scenario: with every one of them
    changed from the thesis' value, each term equals its printed equation by hand (eqs. 3.39-3.47) -- the
    function defaults (the thesis' values) cannot stand in for the scenario's."""
    import dataclasses

    from mitsuba_ir.config.scenario import DEFAULT

    sc = dataclasses.replace(DEFAULT, c_input_f=3e-14, c_output_f=2e-13, transconductance_s=2e-4, cte=0.9999,
                             fpa_pixels=128, pixel_pitch_m=30e-6, ambient_temperature_k=290.0)
    det = detector("insb")
    S, tau = np.array([1e4, 4e6]), 5e-4
    nz = N.noise_terms(S, tau, det, sc)
    assert set(nz) == set(N.NOISE_NAMES) | {"total", "dark_current_e_s"}
    kT = C.k * 77.0
    np.testing.assert_allclose(nz["photon"], np.sqrt(S), rtol=1e-12)
    np.testing.assert_allclose(nz["transfer"], np.sqrt(2 * 1e-4 * 128 * S), rtol=1e-9)
    assert nz["fat_zero"] == pytest.approx(math.sqrt(kT * 3e-14) / C.e, rel=1e-12)
    assert nz["ktc"] == pytest.approx(math.sqrt(kT * 2e-13) / C.e, rel=1e-12)
    assert nz["preamp"] == pytest.approx(2e-13 / C.e * math.sqrt(4 * kT / (3 * 2e-4 * tau)), rel=1e-12)
    assert nz["johnson"] == pytest.approx(math.sqrt(2 * kT * tau / (C.e**2 * 1e3 / (30e-6) ** 2)), rel=1e-12)
    # dark current (eqs. 3.40-3.41): i = D_FM A / q at T_amb scaled by T^3 exp(-Eg/(2kT)) to T_opr
    eg77, eg290 = float(det.bandgap_ev(77.0)), float(det.bandgap_ev(290.0))
    kev = C.k / C.e
    i_amb = 5e-7 * (30e-6) ** 2 / C.e
    i77 = i_amb * (77.0 / 290.0) ** 1.5 * math.exp(-eg77 / (2 * kev * 77.0) + eg290 / (2 * kev * 290.0))
    assert nz["dark_current_e_s"] == pytest.approx(i77, rel=1e-9)
    assert nz["dark"] == pytest.approx(math.sqrt(i77 * tau), rel=1e-9)
    tot = np.sqrt(sum(nz[k] ** 2 for k in N.NOISE_NAMES))
    np.testing.assert_allclose(nz["total"], tot, rtol=1e-12)


def test_short_exposure_turbulence_by_hand():
    """Short-exposure Fried MTF exp[-3.44 (lambda f nu/r0)^(5/3) (1 - alpha (lambda f nu/D)^(1/3))] at one
    frequency, by hand, for alpha = 1 and 0.5; and clipped at 1 beyond (lambda f nu) = D (found by mutation
    testing: nothing exercised the aperture term)."""
    lam, f, r0, D = 4e-6, 6.0, 0.25, 0.6
    nu = 5000.0  # cycles/m in the image plane
    s = lam * f * nu
    for alpha in (1.0, 0.5):
        ref = math.exp(-3.44 * (s / r0) ** (5 / 3) * (1 - alpha * (s / D) ** (1 / 3)))
        got = float(M.turbulence_mtf(nu, lam, f, r0, short_exposure=True, aperture_m=D, alpha=alpha))
        assert got == pytest.approx(ref, rel=1e-12)
    assert float(M.turbulence_mtf(2 * D / (lam * f), lam, f, r0, short_exposure=True, aperture_m=D)) == 1.0


def test_results_as_xarray_with_units(mi_spectral, tmp_path):
    """SpectralImage.to_xarray and CameraResult.to_xarray: dims, units, values equal to the arrays; netCDF
    round trip with plain xarray."""
    xr = pytest.importorskip("xarray")
    from mitsuba_ir.camera.pipeline import run_camera

    img = _uniform_image(2e-3)
    ds = img.to_xarray()
    assert ds["radiance"].dims == ("wavelength", "y", "x") and ds["radiance"].attrs["units"] == "W m-2 sr-1 nm-1"
    assert ds["wavelength"].attrs["units"] == "m" and np.array_equal(ds["radiance"].values, img.radiance)
    res = run_camera(img, "insb", 1e-3)
    cs = res.to_xarray()
    assert np.array_equal(cs["snr"].values, res.snr) and cs["noise_total"].attrs["units"] == "count"
    cs.to_netcdf(tmp_path / "c.nc", engine="h5netcdf")
    back = xr.open_dataset(tmp_path / "c.nc")
    assert np.array_equal(back["signal_e"].values, res.signal_e) and back.attrs["detector"] == "insb"


@pytest.mark.parametrize("alignment,thesis", [("edge_center", False), ("det_center", True)])
def test_fast_camera_path_equals_the_differentiable_one(mi_spectral, alignment, thesis):
    """run_camera's NumPy fast path (radial MTF table, float32 FFTs bin by bin) against the Dr.Jit path
    (closed-form 2-D MTFs, float64 FFTs) on a bright spot over a uniform background: every FPA pixel within
    1e-4 (measured on the default 1024^2 renders: 1.1e-5 MWIR, 1.6e-6 LWIR)."""
    from mitsuba_ir.camera.pipeline import run_camera
    from mitsuba_ir.io.spectral_exr import SpectralImage

    n, os_ = 256, 4
    yy, xx = np.mgrid[:n, :n]
    spot = np.exp(-((yy - 120.3) ** 2 + (xx - 131.7) ** 2) / (2 * 6.0**2))
    L = np.stack([2e-3 + 0.5 * spot, 2e-3 + 0.3 * spot]).astype(np.float32)
    base = _uniform_image(2e-3, n=n, os_=os_)
    img = SpectralImage(base.wavelength_m, {"": L}, base.extra, base.attrs)
    a = run_camera(img, "insb", 1e-3, alignment=alignment, thesis_pixel_mtf=thesis, fast=False)
    b = run_camera(img, "insb", 1e-3, alignment=alignment, thesis_pixel_mtf=thesis, fast=True)
    for k in ("signal_e", "photon_flux", "snr"):
        np.testing.assert_allclose(getattr(b, k), getattr(a, k), rtol=1e-4, err_msg=k)
    np.testing.assert_allclose(b.irradiance_w_m2, a.irradiance_w_m2, rtol=1e-4)
    assert a.signal_dr is not None and b.signal_dr is None


@pytest.mark.parametrize("alignment,thesis", [("edge_center", False), ("det_center", True)])
def test_crop_camera_path_equals_a_full_frame_float64_blur_at_every_pixel(alignment, thesis):
    """run_camera's default path (FFTs of the source's bounding box only, the optics' pass band only, the bins summed
    in frequency space, the FPA sum as a fold of aliases) against an independent full-frame computation: every bin
    blurred on the 2x zero-padded frame in float64 with the closed-form 2-D MTF, weighted and block-summed in real
    space. A hard-edged off-centre source on a non-square frame, one source touching the frame edge: every FPA
    pixel, those just outside the source's box included, within 3e-5 (the blur tails reach the frame edge at
    ~1e-2 of the background here, so dropping them, as a crop with a uniform outside would, fails this).
    (On a frame this small the 2x padding itself wraps tails at ~1e-2 against a 4x padded blur; at the default
    1024^2 film 1.6e-4 MWIR, 3e-5 LWIR: docs/benchmarks.md.)"""
    import scipy.fft as sfft

    from mitsuba_ir.camera.fftconv import rfft_frequencies
    from mitsuba_ir.camera.pipeline import background_radiance, fpa_sum, run_camera, system_mtf
    from mitsuba_ir.io.spectral_exr import SpectralImage

    H, W, os_ = 192, 256, 4
    base = _uniform_image(2e-3, n=8, os_=os_)
    L = np.full((2, H, W), 2e-3, np.float32)
    L[:, 61:139, 97:121] += np.array([0.4, 0.25], np.float32)[:, None, None]  # the target: a bright box
    L[:, 150:157, 200:211] += np.float32(0.05)  # a second, fainter one
    L[:, 0:5, 250:256] += np.float32(0.02)  # one at the frame's corner
    img = SpectralImage(base.wavelength_m, {"": L}, {"A": np.zeros((H, W), np.float32)}, base.attrs)
    res = run_camera(img, "insb", 1e-3, alignment=alignment, thesis_pixel_mtf=thesis)

    a = img.attrs
    opt, det = Optics(), detector("insb")
    lam, dlam, dx = img.wavelength_m, np.diff(a["mitsubaIR.binEdges_nm"]), a["mitsubaIR.imagePlanePixel_m"]
    s_img = opt.focal_length_m * a["mitsubaIR.range_m"] / (a["mitsubaIR.range_m"] - opt.focal_length_m)
    geo = opt.transmission(lam) * opt.a_eff_m2 / s_img**2
    bg = background_radiance(img) * geo
    pad = (2 * H, 2 * W)
    fx, fy = rfft_frequencies(pad, dx)
    w = det.quantum_efficiency(lam) * lam / (C.h * C.c) * dx**2 * dlam
    rate = np.zeros((H, W))
    for k in range(2):
        e = L[k].astype(np.float64) * geo[k] - bg[k]
        blurred = sfft.irfft2(sfft.rfft2(e, s=pad) * system_mtf(lam[k], fx, fy, opt, 25e-6, thesis), s=pad)[:H, :W]
        rate += w[k] * (blurred + bg[k])
    ref = fpa_sum(rate, os_, alignment) * 1e-3
    assert res.signal_e.shape == ref.shape
    rel = np.abs(res.signal_e / ref - 1)
    assert rel.max() < 3e-5, rel.max()
    # the check has teeth: the blur moves the pixels next to the box by far more than the tolerance
    unblurred = fpa_sum(np.tensordot(w, L.astype(np.float64) * geo[:, None, None], axes=1), os_, alignment) * 1e-3
    assert np.abs(unblurred / ref - 1).max() > 0.1
