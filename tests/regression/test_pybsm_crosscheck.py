"""The camera model against pyBSM (Kitware's implementation of the Night Vision Integrated Performance Model's
sensor equations, IBSM; `pybsm` on the package index), set up as the same camera: the thesis' 0.6 m / 6 m
telescope with its 0.2 m obscuration, 25 um InSb pixels, the same QE, transmission, dark current, read noise and
full well. What both compute and how they differ (docs/real_camera.md, "pyBSM"):

* MTFs (diffraction of the obscured aperture, long- and short-exposure turbulence, jitter, smear/drift, detector):
  the same closed forms, equal to 1e-12 at every frequency below the diffraction cutoff (pyBSM takes angular
  frequencies: nu_angular = nu_image x f);
* signal electrons on a uniform scene: pyBSM's focal-plane irradiance is L pi (1 - eta^2) / (1 + 4 F#^2) (Schott's
  form, valid at low F#) at the focal length; ours is L tau A_eff / s_img^2 (pi/4 (D^2 - d^2) / s_img^2 = L pi
  (1 - eta^2) / (4 F#^2) at s_img = f), with s_img the image distance of the render's range (the lens equation): the
  ratio is (1 + 4 F#^2) / (4 F#^2) x (f / s_img)^2, asserted to 1e-7 (the bins given to pyBSM as flat tops 1e-15 m inside their edges: 1.4e-8);
* noise: pyBSM's total is sqrt(photon + dark + quantisation^2 + read^2) with one read-noise number; given our
  read terms in quadrature as its read noise, the totals agree to the signal's ratio above (shot noise) -- and our
  ADC's quantisation noise LSB / sqrt(12) equals pyBSM's full range / (sqrt(12) (2^bits - 1)) for the same range.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pybsm_otf = pytest.importorskip("pybsm.otf", reason="pybsm is in the test extra")
from pybsm.radiance import photon_detector_SNR  # noqa: E402
from pybsm.simulation import Sensor  # noqa: E402

from mitsuba_ir.camera import mtf as M  # noqa: E402
from mitsuba_ir.camera import temporal as T  # noqa: E402
from mitsuba_ir.camera.model import CameraModel  # noqa: E402
from mitsuba_ir.camera.readout import Readout  # noqa: E402
from mitsuba_ir.config.readout import preset  # noqa: E402
from mitsuba_ir.config.scenario import DEFAULT  # noqa: E402
from tests._images import uniform_image  # noqa: E402

OPT = DEFAULT.optics()
D, F, ETA = OPT.aperture_m, OPT.focal_length_m, OPT.obscuration_m / OPT.aperture_m


@pytest.mark.parametrize("lam", [3.2e-6, 4.8e-6, 9.0e-6])
def test_the_mtfs_are_pybsms_closed_forms(lam):
    nu = np.linspace(0.0, 0.98 / (lam * F / D), 41)  # image-plane cycles/m, below the cutoff
    u = (nu * F)[None, :].copy()  # pyBSM: angular frequency [cycles/rad]
    v = np.zeros_like(u)
    pairs = {
        "diffraction": (M.optical_mtf(nu, lam, F / D, ETA),
                        pybsm_otf.circular_aperture_OTF(u=u, v=v, lambda0=lam, D=D, eta=ETA)),
        "turbulence long": (M.turbulence_mtf(nu, lam, F, OPT.r0_m),
                            pybsm_otf.turbulence_OTF(u=u, v=v, lambda0=lam, D=D, r0=OPT.r0_m, alpha=0.0)),
        "turbulence short": (M.turbulence_mtf(nu, lam, F, OPT.r0_m, short_exposure=True, aperture_m=D, alpha=0.5),
                             pybsm_otf.turbulence_OTF(u=u, v=v, lambda0=lam, D=D, r0=OPT.r0_m, alpha=0.5)),
        "jitter": (M.jitter_mtf(nu, 2e-6 * F), pybsm_otf.jitter_OTF(u=u, v=v, s_x=2e-6, s_y=2e-6)),
        "smear": (T.smear_mtf(nu, 0 * nu, 7e-6 * F, 0.0), pybsm_otf.drift_OTF(u=u, v=v, a_x=7e-6, a_y=0.0)),
        "detector": (M.detector_mtf(nu, 0 * nu, 25e-6),
                     pybsm_otf.detector_OTF(u=u, v=v, w_x=25e-6, w_y=25e-6, f=F)),
    }
    for name, (ours, theirs) in pairs.items():
        np.testing.assert_allclose(ours, theirs[0], rtol=0, atol=1e-12, err_msg=name)


def test_signal_and_noise_on_a_uniform_scene_are_pybsms_up_to_the_stated_geometry():
    tau = 1e-3
    img = uniform_image(300.0, 1.0, "mwir", os_=2, n=16)
    cam = CameraModel.for_image(img, "insb", tau)
    lam = np.asarray(img.wavelength_m, float)
    L = img.radiance[:, 0, 0].astype(float) * 1e9  # W m-2 sr-1 m-1
    ours_e = float(np.sum(cam.electron_rate(lam, img.header.bin_widths_nm, img.header.image_plane_pixel_m)
                          * cam.image_gain(lam) * img.radiance[:, 0, 0]) * 4 * tau)  # os^2 = 4 render pixels
    nz = cam.noise(ours_e)
    read = float(cam.read_sigma_e(nz))
    qe = cam.detector.quantum_efficiency(lam)
    # pyBSM integrates with the trapezoid on its wavelength grid: give it each bin as a flat top (two nodes at the
    # bin's edges, 1e-15 m inside), so its integral is our sum over bins
    edges = np.asarray(img.header.bin_edges_nm, float) * 1e-9
    wl = np.ravel([[a + 1e-15, b - 1e-15] for a, b in zip(edges[:-1], edges[1:])])
    rep = np.repeat(np.arange(len(lam)), 2)
    trans = np.asarray(OPT.transmission(lam), float)[rep]
    s = Sensor(name="thesis camera", D=D, f=F, p_x=25e-6, opt_trans_wavelengths=wl, eta=ETA,
               int_time=tau, qe=qe[rep], qe_wavelengths=wl,
               dark_current=float(nz["dark_current_e_s"]), read_noise=read, max_n=int(DEFAULT.full_well_e),
               bit_depth=100.0, cold_shield_temperature=30.0, cold_filter_temperature=30.0)
    s.optics_transmission = trans  # an attribute (the constructor sets it to ones)
    snr = photon_detector_SNR(sensor=s, radiance_wavelengths=wl, target_radiance=L[rep],
                              background_radiance=0.0 * L[rep])
    fnum = F / D
    geometry = (1 + 4 * fnum**2) / (4 * fnum**2) * (F / cam.image_distance_m) ** 2
    dark_e = float(nz["dark_current_e_s"]) * tau
    assert ours_e / (float(snr.tgt_n) - dark_e) == pytest.approx(geometry, rel=1e-7)  # (the flat tops: 1e-8)
    # the noise: shot noise of the signal and the dark charge, and the read noise, as pyBSM adds them
    ours_total = np.sqrt(ours_e + dark_e + read**2)
    theirs = np.sqrt(snr.signal_noise**2 + read**2 + snr.quantization_noise**2)
    assert snr.quantization_noise < 1e-20 * ours_total  # 100 bits: none
    assert ours_total / theirs == pytest.approx(np.sqrt((ours_e + dark_e + read**2)
                                                        / (ours_e / geometry + dark_e + read**2)), rel=1e-7)
    assert float(np.asarray(nz["total"])) == pytest.approx(ours_total, rel=1e-9)  # our seven terms, our total


def test_quantisation_noise_is_pybsms_for_the_same_range():
    from pybsm.noise import quantization_noise

    p = preset("mwir_insb_14bit")
    ro = Readout(p.readout, float(dataclasses.replace(DEFAULT, **p.scenario).full_well_e))
    span_e = ro.max_dn / ro.dn_per_e  # the electrons the ADC's codes span
    assert (1 / ro.dn_per_e) / np.sqrt(12) == pytest.approx(
        quantization_noise(pe_range=span_e, bit_depth=p.readout.adc_bits), rel=1e-12)
