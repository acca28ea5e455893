"""The track's altitude grid for the sky at the target (mitsuba_ir.io.track.SkyGrid) on synthetic skies of known
shape in place of LOWTRAN: exact where the sky is linear in altitude, refined where a midpoint misses, run at the
altitude itself below the finest step, the sun's visibility changing inside an interval, zero and small radiances;
the spectral bins its check averages over and the band means, against independent computations."""
import math

import numpy as np
import pytest

from mitsuba_ir.config.scenario import BANDS, DEFAULT
from mitsuba_ir.io import track

LAM = np.linspace(3e-6, 13e-6, 60)


class Sky:
    """sky_at_target's stand-in: the radiance from two zenith angles and the direct sun as functions of the altitude
    [m]; counts its runs; refuses altitude 0 as the real one does."""

    def __init__(self, incident, sun=None, lit_above=None):
        self.incident, self.sun, self.lit_above, self.calls = incident, sun, lit_above, []

    def __call__(self, h, model, aerosol, visibility_m, sun, run=None):
        if h <= 0:
            raise ValueError("need 0 <= observer_altitude_m < target_altitude_m")
        self.calls.append(h)
        lit = self.sun is not None and (self.lit_above is None or h > self.lit_above)
        inc = np.array([self.incident(h) * (1 + 0.1 * j) * (1 + LAM * 1e5) for j in range(2)])
        return {"incident": inc, "solar_incident": 0.1 * inc, "wavelength_m": LAM, "keys": [f"k{h:g}"],
                "solar_irradiance": self.sun(h) * (1 + 0 * LAM) if lit else None}


@pytest.fixture
def sky(monkeypatch):
    def install(*a, **k):
        s = Sky(*a, **k)
        monkeypatch.setattr(track, "sky_at_target", s)
        return s
    return install


def test_a_sky_linear_in_altitude_is_interpolated_exactly_between_200_m_nodes(sky):
    s = sky(lambda h: 100.0 + 0.01 * h, sun=lambda h: 5.0 + 1e-4 * h)
    g = track.SkyGrid(DEFAULT, sun=object())
    got = g.at(4321.0)
    np.testing.assert_allclose(got["incident"], s(4321.0, *[None] * 4)["incident"], rtol=1e-12)
    np.testing.assert_allclose(got["solar_irradiance"], 5.0 + 1e-4 * 4321.0, rtol=1e-12)
    np.testing.assert_allclose(got["solar_incident"], 0.1 * got["incident"], rtol=1e-12)
    assert got["notes"] == ("sky at the target: linear between LOWTRAN runs at 4200 and 4400 m (the midpoint's run "
                            "within 0.00% in every band mean)",)
    assert got["keys"] == ["k4200", "k4400"] and g.worst == pytest.approx(0.0, abs=1e-12)
    assert sorted(set(s.calls[:3])) == [4200.0, 4300.0, 4400.0]
    assert g.at(4400.0)["notes"] == () and g.run(4400.0) is g.run(4400.0 + 1e-6)  # a node itself is its run


@pytest.mark.parametrize("curvature, nodes", [(2e-7, (4200, 4400)), (2e-6, (4300, 4400)), (8e-6, (4300, 4350)),
                                              (1.5e-4, (4300, 4325))])
def test_a_curved_sky_halves_the_interval_until_its_midpoint_agrees(sky, curvature, nodes):
    """sky = 100 (1 + c (h - 4000)^2): the midpoint's miss is c (step / 2)^2 / (1 + ...) -- halved until within
    0.5 %, down to 25 m."""
    sky(lambda h: 100.0 * (1 + curvature * (h - 4000.0) ** 2))
    got = track.SkyGrid(DEFAULT, None).at(4321.0)
    assert got["notes"][0].startswith(f"sky at the target: linear between LOWTRAN runs at {nodes[0]} and {nodes[1]} m")


def test_below_the_finest_step_the_altitude_is_run_itself_in_a_bounded_number_of_runs(sky):
    s = sky(lambda h: 100.0 * (1 + 1.0 * math.sin(h / 3.0) ** 2))  # no interval of 25 m is linear
    got = track.SkyGrid(DEFAULT, None).at(4321.0)
    # the nodes and midpoints of 200, 100, 50 and 25 m (4200 4400 4300, 4350, 4325, 4312.5: the ends shared), then
    # the altitude itself: not one level finer
    assert got["notes"] == () and s.calls == [4200.0, 4400.0, 4300.0, 4350.0, 4325.0, 4312.5, 4321.0]
    np.testing.assert_allclose(got["incident"], Sky(s.incident)(4321.0, *[None] * 4)["incident"])


def test_the_first_interval_above_the_ground_is_run_at_the_altitude(sky):
    s = sky(lambda h: 100.0 + h)
    assert track.SkyGrid(DEFAULT, None).at(150.0)["notes"] == () and s.calls == [150.0]


def test_a_sun_that_rises_inside_an_interval_is_never_interpolated(sky):
    """Dark at 4250 m and below, lit above: the interval 4200-4400 m is refined until its ends agree, or the
    altitude is run itself; what comes back has the sun exactly when the altitude's own run has it."""
    sky(lambda h: 100.0, sun=lambda h: 5.0, lit_above=4250.0)
    g = track.SkyGrid(DEFAULT, sun=object())
    for h in (4230.0, 4262.5, 4321.0):
        got = g.at(h)
        assert (got["solar_irradiance"] is not None) is (h > 4250.0), h


def test_the_direct_sun_alone_curving_refines_the_grid(sky):
    sky(lambda h: 100.0, sun=lambda h: 5.0 * (1 + 1e-4 * (h - 4000.0) ** 2))
    got = track.SkyGrid(DEFAULT, sun=object()).at(4321.0)
    assert not got["notes"][0].startswith("sky at the target: linear between LOWTRAN runs at 4200 and 4400")


def test_zero_and_small_radiances(sky):
    """A zenith angle whose radiance is zero everywhere is skipped by the check (no division by zero); radiances far
    below 1 W m-2 sr-1 m-1 are checked like any other; an all-zero sky is exact."""
    s = sky(lambda h: 1e-3 * (1 + 1e-4 * (h - 4000.0) ** 2))
    assert not track.SkyGrid(DEFAULT, None).at(4321.0)["notes"][0].startswith(
        "sky at the target: linear between LOWTRAN runs at 4200 and 4400")
    s.incident = lambda h: 0.0 * h
    got = track.SkyGrid(DEFAULT, None).at(4321.0)
    assert got["notes"][0].startswith("sky at the target: linear between LOWTRAN runs at 4200 and 4400")
    s.incident = lambda h: 100.0 + 0.01 * h
    inner = s.__call__

    def one_dark(*a, **k):
        r = inner(*a, **k)
        r["incident"][1] = 0.0
        return r
    s.__class__ = type("DarkSky", (Sky,), {"__call__": lambda self, *a, **k: one_dark(*a, **k)})
    assert track.SkyGrid(DEFAULT, None).at(4321.0)["notes"][0].startswith(
        "sky at the target: linear between LOWTRAN runs at 4200 and 4400")


def test_the_bin_means_and_band_means_are_the_interpolated_spectra_averaged():
    lam = np.linspace(2.9e-6, 13.2e-6, 130)
    v = np.sin(lam * 1.3e6) + 2.0
    W = track._bin_means(lam)
    assert W.shape == (2 * track.SKY_CHECK_BINS, len(lam))
    want = []
    for b in BANDS.values():
        e = np.linspace(b.lo_m, b.hi_m, track.SKY_CHECK_BINS + 1)
        want += [np.mean(np.interp(np.linspace(lo, hi, 101), lam, v)) for lo, hi in zip(e[:-1], e[1:])]
    np.testing.assert_allclose(W @ v, want, rtol=1e-13)

    class Atm:
        wavelength_m, tau = lam, v
    for b in BANDS.values():
        assert track.band_mean(Atm, "tau", b) == pytest.approx(
            np.mean(np.interp(np.linspace(b.lo_m, b.hi_m, 801), lam, v)), rel=1e-14)
