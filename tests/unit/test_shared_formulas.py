"""The formulas every path shares, each against an independent computation (docs/architecture.md, "One definition
each")."""
import math

import numpy as np
import pytest
import scipy.constants as C


def test_signal_weight_counts_photons_and_electrons():
    """eta lambda/(hc) dx^2 dlambda: 1 W/(m^2 nm) on a 10 um pixel over a 2 nm bin at 4 um is
    1 W/m^2/nm x 1e-10 m^2 x 2 nm / (h c / 4 um) photons/s; eta scales it."""
    from mitsuba_ir.camera.signal import signal_weight

    e_photon = C.Planck * C.speed_of_light / 4e-6  # J
    want = 1.0 * (10e-6) ** 2 * 2.0 / e_photon
    assert float(signal_weight(np.array([4e-6]), np.array([2.0]), 10e-6)[0]) == pytest.approx(want, rel=1e-14)
    assert float(signal_weight(np.array([4e-6]), np.array([2.0]), 10e-6, 0.7)[0]) == pytest.approx(0.7 * want,
                                                                                                   rel=1e-14)


def test_image_gain_is_the_closed_form_image_irradiance():
    """tau_opt tau_f A_eff / s_img^2 equals physics.analytic.image_irradiance per unit radiance (eq. 3.31)."""
    from mitsuba_ir.camera.signal import image_gain
    from mitsuba_ir.config.optics import Optics
    from mitsuba_ir.physics.analytic import image_irradiance

    opt = Optics(tau_opt=0.8, tau_filter=0.9)
    lam = np.array([3.5e-6, 4.0e-6])
    want = image_irradiance(1.0, math.pi / 4 * (0.6**2 - 0.2**2), 6.002, 0.8, 0.9)
    np.testing.assert_allclose(image_gain(opt, lam, 6.002), want, rtol=1e-14)


def test_hotspot_law_values():
    """T(0) = T_peak; T(sigma) = T_body + (T_peak - T_body) e^-1/2; T(inf) = T_body; the weight is even in r."""
    from mitsuba_ir.physics.hotspot import hotspot_temperature, hotspot_weight

    s = 0.0254
    assert hotspot_temperature(0.0, 800.0, 300.0, s) == 800.0
    assert hotspot_temperature(s * s, 800.0, 300.0, s) == pytest.approx(300.0 + 500.0 * math.exp(-0.5), rel=1e-15)
    assert hotspot_temperature(np.inf, 800.0, 300.0, s) == 300.0
    r = np.linspace(-3 * s, 3 * s, 13)
    np.testing.assert_array_equal(hotspot_weight(r**2, s), hotspot_weight((-r) ** 2, s))


def test_hotspot_law_in_drjit_matches_numpy(mi_spectral):
    """The plugin's Dr.Jit evaluation of the same function equals NumPy's to float32 rounding."""
    import drjit as dr

    from mitsuba_ir.physics.hotspot import hotspot_weight

    r2 = np.linspace(0.0, 0.01, 50)
    got = np.asarray(hotspot_weight(mi_spectral.Float(r2), mi_spectral.Float(0.0254), dr))
    np.testing.assert_allclose(got, hotspot_weight(r2, 0.0254), rtol=2e-6)


def test_band_planck_over_a_temperature_range_is_exact_at_its_ends():
    """BandPlanck.from_quadrature (the baseline's table over the range of its temperatures): exact at the range's
    ends (table nodes: to the rounding of exp(ln B)), within 1e-7 of direct quadrature inside, and refuses temperatures outside."""
    from mitsuba_ir.physics.band_planck import BandPlanck
    from mitsuba_ir.physics.bins import Bins

    fine, q = Bins(8.5e-6, 12e-6, 4).quadrature()
    bp = BandPlanck.from_quadrature(fine, q, 4096, (300.0, 800.0))
    T = np.array([300.0, 412.3, 567.0, 800.0])
    b = bp(T)
    np.testing.assert_allclose(b[:, [0, 3]], bp.direct(T[[0, 3]]), rtol=1e-11)  # exp(ln x): rounding only
    np.testing.assert_allclose(b, bp.direct(T), rtol=1e-7)
    with pytest.raises(ValueError, match="outside"):
        bp(np.array([299.0]))


def test_every_band_has_a_detector_that_sees_it():
    """BAND_DETECTOR pairs each band with a detector whose cutoff (at the operating temperature) lies beyond the
    band's long edge, and DETECTOR_BAND inverts it."""
    from mitsuba_ir.camera.detectors import detector
    from mitsuba_ir.config.scenario import BAND_DETECTOR, BANDS, DETECTOR_BAND

    assert set(BAND_DETECTOR) == set(BANDS)
    for band, det in BAND_DETECTOR.items():
        assert detector(det).cutoff_m() > BANDS[band].hi_m
        assert DETECTOR_BAND[det] == band


@pytest.mark.slow
def test_band_planck_table_builds_in_bounded_memory():
    """The default table of a 16-bin band (4097 quadrature nodes x 20000 temperature nodes) builds within 400 MB of
    peak memory in a fresh process (built in one piece it took 4.7 GB, the retrieval's peak at any film size), and
    blockwise it equals the direct quadrature at its nodes."""
    import subprocess
    import sys

    code = ("import numpy as np\nfrom mitsuba_ir.physics.band_planck import BandPlanck\n"
            "hwm = lambda: int(next(l for l in open('/proc/self/status') if l.startswith('VmHWM')).split()[1])\n"
            "h0 = hwm(); bp = BandPlanck(3.4e-6, 4.2e-6, 16); h1 = hwm()\n"
            "T = 1.0 / bp.u[[0, 255, 256, 19999]]\n"
            "print((h1 - h0) / 1024, float(np.max(np.abs(bp(T) / bp.direct(T) - 1))))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    mb, rel = map(float, p.stdout.split())
    assert mb < 400, f"the table build took {mb:.0f} MB"
    assert rel < 1e-11  # the nodes either side of a block boundary (255 | 256) as exact as the others
