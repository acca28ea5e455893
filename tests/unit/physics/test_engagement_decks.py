"""The engagement's LOWTRAN7 paths (mitsuba_ir.physics.atmosphere.for_engagement and its geometry), checked without
LOWTRAN: a recording stand-in for the runs shows which card decks an engagement asks for (every field the manual
defines: path type, heights, zenith, model, aerosol, visibility, wavenumbers, the sun's angle against each path)
and how their results are assembled (the azimuthal mean of the sky by the trapezoid rule, the solar parts, the
source line, the notes); the line of sight's geometry against the law of cosines at its exact ends; the refracted
ray's solve against a ray of known bending; every bound of the engagement's inputs at its ends."""
import hashlib
import math

import numpy as np
import pytest

from mitsuba_ir.physics import atmosphere as am
from mitsuba_ir.physics.lowtran7 import Deck
from mitsuba_ir.physics.sun import SunPosition

LAM = np.array([3e-6, 4e-6, 9e-6, 11e-6])


class Recorder:
    """A stand-in for LOWTRAN7: records each deck and returns arrays that identify it (the transmittance from the
    path type and zenith, the path radiance from the relative azimuth, the solar part from the sun's zenith), a
    key from its cards, and a traced range of 1 km per degree of zenith."""

    def __init__(self):
        self.decks = []

    def __call__(self, deck: Deck) -> dict:
        self.decks.append(deck)
        one = np.ones(len(LAM))
        return {"wavelength_m": LAM, "transmittance": one * (deck.itype / 10 + deck.angle_deg / 1000),
                "path_radiance": one * (1.0 + deck.relative_azimuth_deg) + LAM * 1e5,
                "solar_path_radiance": one * (0.5 * deck.sun_zenith_deg if deck.iemsct == 2 else 0.0),
                "solar_irradiance": one * (7.0 if deck.iemsct == 3 else 0.0), "range_km": deck.angle_deg,
                "key": hashlib.sha256(deck.cards().encode()).hexdigest()[:6]}


def _common(**kw):
    return dict(model=2, ihaze=4, vis_km=23.0, v1_cm=760.0, v2_cm=3340.0, dv_cm=20.0) | kw


def test_the_thermal_engagement_asks_for_the_two_lines_of_sight_and_the_sky_at_the_target():
    """Without a sun: the observer -> target slant path (ITYPE 2, H1, H2 in km, the zenith), the observer -> space
    path along it (ITYPE 3), and the sky at the target from each incident zenith angle (ITYPE 3 from H2), all
    thermal (IEMSCT 1) in the scenario's model atmosphere, aerosol, visibility [km] and wavenumbers."""
    rec = Recorder()
    atm = am.for_engagement(observer_altitude_m=1500.0, target_altitude_m=13.9e3, zenith_deg=30.0, run=rec,
                            wavenumber_cm=(800.0, 3000.0, 10.0), model="tropical", aerosol="rural",
                            visibility_m=5e3)
    c = _common(model=1, ihaze=1, vis_km=5.0, v1_cm=800.0, v2_cm=3000.0, dv_cm=10.0)
    want = [Deck(itype=2, iemsct=1, h1_km=1.5, h2_km=13.9, angle_deg=30.0, **c),
            Deck(itype=3, iemsct=1, h1_km=1.5, angle_deg=30.0, **c)]
    want += [Deck(itype=3, iemsct=1, h1_km=13.9, angle_deg=z, **c) for z in am.INCIDENT_ZENITHS_DEG]
    assert rec.decks == want
    assert atm.notes == ("thermal radiance only: no solar term (IEMSCT 1)",) and atm.sun is None
    keys = ",".join(rec(d)["key"] for d in want)
    assert atm.source == ("lowtran7 tropical, aerosol rural 5 km, observer 1500 m, target 13900 m, zenith 30 deg, "
                          f"no sun [runs {keys}]")
    np.testing.assert_allclose(atm.tau, 0.2 + 0.03)
    assert atm.specular_zenith_deg == 28.4
    none = Recorder()
    clear = am.for_engagement(aerosol="none", visibility_m=9e3, run=none, specular_zenith_deg=None)
    assert {d.ihaze for d in none.decks} == {0} and {d.vis_km for d in none.decks} == {0.0}
    assert clear.specular_zenith_deg is None and "aerosol none, observer" in clear.source
    assert none.decks[0].angle_deg == 28.2 and none.decks[0].model == 2  # the thesis' defaults


def test_with_a_sun_every_path_carries_its_relative_azimuth_and_the_sky_is_the_trapezoid_mean():
    """With a sun: every path in IEMSCT 2 with the sun's zenith, the day, and the sun's azimuth minus the path's
    (wrapped into [-180, 180]: the line of sight's for both lines of sight, each of SKY_AZIMUTHS_DEG for the sky
    between the zenith and the nadir, which need one); the sky is the trapezoid mean over those azimuths (an
    independent np.trapezoid), its solar part apart; the direct sun (IEMSCT 3 at the target, the sun's zenith) in
    ``solar_irradiance``; the source and notes name them."""
    rec = Recorder()
    sun = SunPosition(30.0, 10.0, 195)
    atm = am.for_engagement(zenith_deg=28.2, sun=sun, los_azimuth_deg=350.0, run=rec)
    c = _common(sun_zenith_deg=30.0, iday=195)
    assert rec.decks[0] == Deck(itype=2, iemsct=2, h1_km=0.0, h2_km=13.9, angle_deg=28.2, relative_azimuth_deg=20.0, **c)
    assert rec.decks[1] == Deck(itype=3, iemsct=2, h1_km=0.0, angle_deg=28.2, relative_azimuth_deg=20.0, **c)
    sky = []
    for z in am.INCIDENT_ZENITHS_DEG:
        azs = (0.0,) if z in (0.0, 180.0) else am.SKY_AZIMUTHS_DEG
        sky += [Deck(itype=3, iemsct=2, h1_km=13.9, angle_deg=z, relative_azimuth_deg=(a + 180.0) % 360.0 - 180.0,
                     **c) for a in azs]  # (180 written as -180: the same half-plane for LOWTRAN)
    direct = Deck(iemsct=3, h1_km=13.9, angle_deg=30.0, iday=195, **_common())
    assert rec.decks[2:] == sky + [direct]
    az = np.array(am.SKY_AZIMUTHS_DEG)
    mean_path = np.trapezoid(1.0 + (az + 180.0) % 360.0 - 180.0, az) / (az[-1] - az[0])
    for j, z in enumerate(am.INCIDENT_ZENITHS_DEG):
        want = (1.0 if z in (0.0, 180.0) else mean_path) + LAM * 1e5 + 15.0
        np.testing.assert_allclose(atm.incident[j], want, rtol=1e-12)
        np.testing.assert_allclose(atm.solar_incident[j], 15.0)
    np.testing.assert_allclose(atm.path_target, 21.0 + LAM * 1e5 + 15.0)
    np.testing.assert_allclose(atm.solar_path_target, 15.0)
    np.testing.assert_allclose(atm.path_space, 21.0 + LAM * 1e5 + 15.0)
    np.testing.assert_allclose(atm.solar_irradiance, 7.0)
    assert atm.sun is sun and ", sun zenith 30.000 azimuth 10.000 deg (line of sight 350) day 195 [runs " in atm.source
    assert atm.source.endswith(f"{rec(direct)['key']}]") and len(atm.source.split("[runs ")[1].split(",")) == 33
    assert atm.notes[0].startswith("thermal radiance + solar single scattering (IEMSCT 2; sun at zenith 30.00 deg, "
                                   "azimuth 10.00 deg, day 195); direct sun at the target (IEMSCT 3)")
    assert not atm.notes[0].endswith("none")
    assert atm.notes[1] == f"incident profiles: azimuthal means over {len(am.SKY_AZIMUTHS_DEG)} relative azimuths"
    assert atm.notes[0] == ("thermal radiance + solar single scattering (IEMSCT 2; sun at zenith 30.00 deg, azimuth "
                            "10.00 deg, day 195); direct sun at the target (IEMSCT 3)")
    for sun_az, los, rel in ((100.0, 40.0, 60.0), (10.0, 200.0, 170.0), (200.0, 10.0, -170.0), (100.12345, 40.0, 60.123)):
        r = Recorder()
        am.for_engagement(sun=SunPosition(30.0, sun_az, 195), los_azimuth_deg=los, run=r)
        assert r.decks[0].relative_azimuth_deg == rel and r.decks[1].relative_azimuth_deg == rel
    r = Recorder()  # the thesis' line of sight (40 deg east of north) by default, and every path in its atmosphere
    am.for_engagement(sun=SunPosition(30.0, 100.0, 195), run=r, model="subarctic-winter", aerosol="urban",
                      visibility_m=7e3, observer_altitude_m=250.0)
    assert r.decks[0].relative_azimuth_deg == 60.0
    assert {(d.model, d.ihaze, d.vis_km, d.v1_cm) for d in r.decks} == {(5, 5, 7.0, 760.0)}
    assert r.decks[0].h1_km == 0.25 and r.decks[-1] == Deck(iemsct=3, h1_km=13.9, angle_deg=30.0, iday=195,
                                                            **_common(model=5, ihaze=5, vis_km=7.0))


def test_a_sun_below_the_targets_horizon_sends_no_direct_sun():
    """The target at 13.9 km sees the horizon 93.78 deg from its zenith: a sun at 93.7 deg still shines on it (its
    IEMSCT 3 run made), one at 93.9 deg does not (no run; zero irradiance; the note says so)."""
    h = am.horizon_zenith_deg(13.9e3)
    assert h == pytest.approx(90.0 + math.degrees(math.acos(am.EARTH_RADIUS_M / (am.EARTH_RADIUS_M + 13.9e3))))
    for z, lit in ((h - 0.05, True), (h + 0.05, False)):
        rec = Recorder()
        atm = am.for_engagement(sun=SunPosition(z, 100.0, 195), run=rec)
        assert (rec.decks[-1].iemsct == 3) is lit
        assert np.all(atm.solar_irradiance == (7.0 if lit else 0.0))
        assert atm.notes[0].endswith(": below the target's horizon, none") is (not lit)
        keys = atm.source.split("[runs ")[1].rstrip("]").split(",")
        direct = Recorder()(Deck(iemsct=3, h1_km=13.9, angle_deg=z, iday=195, **_common()))["key"]
        assert (direct in keys) is lit and len(keys) == 32 + lit


def test_an_engagement_given_its_range_traces_the_refracted_ray_first():
    """Given the range: the refracted ray's traces are transmittance-only slant paths (IEMSCT 0, ITYPE 2 from H1
    to H2 in the scenario's atmosphere), then the engagement's paths along the solved zenith; the source names the
    range, the notes the apparent and the straight zenith angles."""
    rec = Recorder()

    def run(deck):  # a ray bent by 0.2 deg: it reaches the target when it leaves 0.2 deg above the straight line
        r = rec(deck)
        if deck.iemsct == 0:
            r["range_km"] = 1e-3 * _straight_range(1e3 * deck.h1_km, 1e3 * deck.h2_km, deck.angle_deg + 0.2)
        return r
    atm = am.for_engagement(observer_altitude_m=400.0, target_altitude_m=5e3, range_m=20e3, run=run,
                            model="tropical", wavenumber_cm=(900.0, 3000.0, 10.0))
    straight = am.line_of_sight_zenith_deg(400.0, 5e3, 20e3)
    traces = [d for d in rec.decks if d.iemsct == 0]
    assert 3 <= len(traces) and rec.decks[:len(traces)] == traces
    c = _common(model=1, v1_cm=900.0, v2_cm=3000.0, dv_cm=10.0)
    assert all(d == Deck(itype=2, iemsct=0, h1_km=0.4, h2_km=5.0, angle_deg=d.angle_deg, **c) for d in traces)
    tgt = rec.decks[len(traces)]
    assert tgt.itype == 2 and tgt.iemsct == 1 and tgt.angle_deg == pytest.approx(straight - 0.2, abs=2e-4)
    assert rec.decks[len(traces) + 1].angle_deg == tgt.angle_deg
    assert f"observer 400 m, target 5000 m, range 20000 m, zenith {tgt.angle_deg:g} deg, no sun" in atm.source
    assert atm.notes[-1] == (f"line of sight: the refracted ray reaching the target 20000 m away, apparent zenith "
                             f"{tgt.angle_deg:.4f} deg at the observer (the straight line's {straight:.4f} deg)")
    with pytest.raises(am.AtmosphereError, match="^give the zenith angle or the range of the engagement, not both$"):
        am.for_engagement(zenith_deg=30.0, range_m=20e3, run=rec)
    with pytest.raises(am.AtmosphereError, match=r"^zenith_deg must be in \[0, 90\)"):
        am.for_engagement(zenith_deg=95.0, run=rec)


def _straight_range(h0, h1, zenith_deg):
    """The straight line's length from ``h0`` at ``zenith_deg`` to the altitude ``h1`` (a sphere of LOWTRAN's
    radius): the root of r1^2 = r0^2 + s^2 + 2 r0 s cos z."""
    r0, r1 = am.EARTH_RADIUS_M + h0, am.EARTH_RADIUS_M + h1
    c = math.cos(math.radians(zenith_deg))
    return -r0 * c + math.sqrt(r0 * r0 * c * c + r1 * r1 - r0 * r0)


@pytest.mark.parametrize("h0, h1, s", [(0.0, 13.9e3, 15794.0), (0.0, 2.83, 5e3), (3e3, 3.2e3, 4e4),
                                       (100.0, 9e4, 1.2e5)])
def test_the_straight_line_zenith_angle_is_the_law_of_cosines(h0, h1, s):
    z = am.line_of_sight_zenith_deg(h0, h1, s)
    assert _straight_range(h0, h1, z) == pytest.approx(s, rel=1e-9)


def test_the_line_of_sight_at_its_exact_ends():
    """Straight up (range = the height difference) is zenith 0 exactly; a target exactly on the observer's
    horizontal plane (r1^2 = r0^2 + s^2: a 3-4-5 triangle of integers, exact in binary) and any beyond it are
    refused, as are a range shorter than the height difference, a range <= 0 and a non-finite one."""
    assert am.line_of_sight_zenith_deg(0.0, 1000.0, 1000.0) == 0.0
    assert _straight_range(0.0, 0.25, am.line_of_sight_zenith_deg(0.0, 0.25, 0.5)) == pytest.approx(0.5, rel=1e-6)
    k = (am.EARTH_RADIUS_M + 2.0) / 3
    assert k == int(k)
    r1 = 5 * k
    with pytest.raises(am.AtmosphereError, match="no line of sight"):
        am.line_of_sight_zenith_deg(2.0, r1 - am.EARTH_RADIUS_M, 4 * k)
    assert am.line_of_sight_zenith_deg(2.0, r1 - am.EARTH_RADIUS_M, 4 * k * (1 - 1e-6)) < 90.0
    for s in (999.0, 0.0, -5.0, float("nan"), float("inf")):
        with pytest.raises(am.AtmosphereError, match="slant range must be finite and > 0|no line of sight"):
            am.line_of_sight_zenith_deg(0.0, 1000.0, s)
    with pytest.raises(am.AtmosphereError, match="must be finite and > 0 m, got 0"):
        am.line_of_sight_zenith_deg(0.0, 1000.0, 0.0)
    with pytest.raises(am.AtmosphereError, match="the range must exceed the height difference"):
        am.line_of_sight_zenith_deg(0.0, 1000.0, 999.0)
    with pytest.raises(am.AtmosphereError, match="no line of sight reaches a target at 1 m from 0 m over 10000 m"):
        am.line_of_sight_zenith_deg(0.0, 1.0, 1e4)  # below the observer's horizon


def test_the_horizon_of_an_altitude():
    assert am.horizon_zenith_deg(0.0) == 90.0 and am.horizon_zenith_deg(-50.0) == 90.0
    for h in (0.4, 1e4):
        assert am.horizon_zenith_deg(h) == pytest.approx(
            90.0 + math.degrees(math.acos(am.EARTH_RADIUS_M / (am.EARTH_RADIUS_M + h))), rel=1e-14)


class Ray:
    """A traced ray of known bending: from ``h0`` at zenith z it reaches ``h1`` after the straight line's length at
    zenith z + ``bend``; it counts its traces."""

    def __init__(self, h0, h1, bend):
        self.h0, self.h1, self.bend, self.n = h0, h1, bend, 0

    def __call__(self, z):
        self.n += 1
        if self.h0 == 0.0 and z > 90.0:
            raise RuntimeError(f"LOWTRAN7 refuses a ray from the ground at zenith {z} > 90 deg")
        return _straight_range(self.h0, self.h1, z + self.bend)


@pytest.mark.parametrize("h0, h1, s, bend, most", [(0.0, 2.8346, 5e3, 0.0038, 8), (0.0, 195.4, 4e4, 0.13, 8),
                                                   (3e3, 3205.9, 2e4, 0.02, 8), (0.0, 5e3, 2e4, 0.4, 9),
                                                   (3e3, 3437.7, 5e3, -0.01, 6), (0.0, 2.8346, 5e3, -0.0005, 8),
                                                   (0.0, 9e4, 90010.0, 0.3, 8)])
def test_the_refracted_zenith_is_found_in_a_few_traces(h0, h1, s, bend, most):
    """Against rays of known bending (grazing to 14 deg up; a negative bending is LOWTRAN's single-precision trace
    falling short of the chord): the solved zenith's ray ends within 1 m of the range, the angle is the straight
    line's minus the bending to the range's precision, written to 1e-7 deg, and the Illinois method needs at most
    ``most`` traces (plain regula falsi, which keeps one end, needs up to 30 on these)."""
    ray = Ray(h0, h1, bend)
    z = am.refracted_zenith_deg(h0, h1, s, ray)
    straight = am.line_of_sight_zenith_deg(h0, h1, s)
    assert abs(ray(z) - s) <= am.RANGE_TOLERANCE_M
    assert z == round(z, 7) and ray.n - 1 <= most
    dz = 1.0 / abs((ray(z + 1e-6) - ray(z)) / 1e-6)  # the zenith change per metre of range here
    assert z == pytest.approx(straight - bend, abs=2 * dz + 2e-7)


def test_the_refracted_zenith_of_a_straight_ray_is_the_straight_line_and_an_unreachable_target_is_named():
    ray = Ray(0.0, 5e3, 0.0)
    assert am.refracted_zenith_deg(0.0, 5e3, 2e4, ray) == round(am.line_of_sight_zenith_deg(0.0, 5e3, 2e4), 7)
    assert ray.n == 2
    straight = am.line_of_sight_zenith_deg(0.0, 5e3, 2e4)
    with pytest.raises(am.AtmosphereError, match=rf"^no refracted ray from 0 m reaches 5000 m at 20000 m \(traced "
                                                 rf"1000000000 m at zenith {straight - 1:.4f} deg and 1000000000 m at "
                                                 rf"{straight:.4f} deg\)$"):
        am.refracted_zenith_deg(0.0, 5e3, 2e4, lambda z: 1e9)
    with pytest.raises(am.AtmosphereError, match="no refracted ray"):
        am.refracted_zenith_deg(0.0, 5e3, 2e4, lambda z: 10.0)


@pytest.mark.parametrize("kw, ok", [
    (dict(observer_altitude_m=0.0), True), (dict(observer_altitude_m=-1.0), False),
    (dict(observer_altitude_m=13.9e3), False), (dict(target_altitude_m=100e3), True),
    (dict(target_altitude_m=100e3 + 1.0), False), (dict(zenith_deg=0.0), True), (dict(zenith_deg=89.999), True),
    (dict(zenith_deg=90.0), False), (dict(zenith_deg=-0.1), False), (dict(visibility_m=0.0), True),
    (dict(visibility_m=0.5), True), (dict(visibility_m=-1.0), False)])
def test_the_engagements_bounds_at_their_ends(kw, ok):
    call = dict(observer_altitude_m=0.0, target_altitude_m=13.9e3, zenith_deg=28.2, model="midlatitude-summer",
                aerosol="maritime", visibility_m=23e3, los_azimuth_deg=40.0) | kw
    if ok:
        am._check_engagement(**call)
    else:
        with pytest.raises(am.AtmosphereError, match=list(kw)[0].split("_")[0]):
            am._check_engagement(**call)


def test_every_bad_engagement_input_is_named():
    base = dict(observer_altitude_m=0.0, target_altitude_m=13.9e3, zenith_deg=28.2, model="midlatitude-summer",
                aerosol="maritime", visibility_m=23e3, los_azimuth_deg=40.0)
    for name in ("observer_altitude_m", "target_altitude_m", "zenith_deg", "visibility_m", "los_azimuth_deg"):
        for v in (float("nan"), float("inf")):
            with pytest.raises(am.AtmosphereError, match=f"^{name} must be finite, got {v}$"):
                am._check_engagement(**(base | {name: v}))
    with pytest.raises(am.AtmosphereError, match="^model must be one of tropical, midlatitude-summer, "):
        am._check_engagement(**(base | {"model": "martian"}))
    with pytest.raises(am.AtmosphereError, match="^aerosol must be one of none, rural, navy-maritime, maritime, "):
        am._check_engagement(**(base | {"aerosol": "volcanic"}))
    with pytest.raises(am.AtmosphereError, match=r"^need 0 <= observer_altitude_m < target_altitude_m <= 100 km, "
                                                 r"got 5000 and 1000 m$"):
        am._check_engagement(**(base | {"observer_altitude_m": 5e3, "target_altitude_m": 1e3}))
    with pytest.raises(am.AtmosphereError, match=r"^zenith_deg must be in \[0, 90\) \(the target is above the "
                                                 r"observer\), got 95$"):
        am._check_engagement(**(base | {"zenith_deg": 95}))
    with pytest.raises(am.AtmosphereError, match=r"^visibility_m must be >= 0 \(0: the aerosol model's own\), got -1$"):
        am._check_engagement(**(base | {"visibility_m": -1}))


def test_the_trapezoid_weights_and_the_azimuth_wrap():
    """The trapezoid rule's weights for the mean over nodes (sum 1; uneven nodes; one node weight 1), and the
    wrap of an azimuth into [-180, 180)."""
    x = np.array([0.0, 30.0, 90.0, 180.0])
    w = am._trapezoid_weights(x)
    f = np.array([1.0, 4.0, -2.0, 3.0])
    assert np.sum(w * f) == pytest.approx(np.trapezoid(f, x) / 180.0, rel=1e-14) and w.sum() == pytest.approx(1.0)
    np.testing.assert_array_equal(am._trapezoid_weights([5]), [1.0])
    assert am._trapezoid_weights([0, 1]).dtype == float
    for a, want in ((0.0, 0.0), (190.0, -170.0), (-190.0, 170.0), (540.0, -180.0), (359.5, -0.5), (90.0, 90.0)):
        assert am._wrap180(a) == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize("shape", ["convex", "concave"])
def test_the_illinois_solve_halves_whichever_end_it_keeps(shape):
    """A traced range convex in the zenith keeps the regula falsi's one end, a concave one the other: the Illinois
    method halves the kept end's weight either way and finds the root within 1 m in at most 9 traces (plain regula
    falsi: 40 and more)."""
    n = [0]
    z0 = am.line_of_sight_zenith_deg(0.0, 5e3, 2e4) - 0.3

    def traced(z):
        n[0] += 1
        x = (z - z0) * 3.0
        return 2e4 + 1e4 * (math.expm1(x) if shape == "convex" else -math.expm1(-x))
    z = am.refracted_zenith_deg(0.0, 5e3, 2e4, traced)
    assert abs(traced(z) - 2e4) <= 1.0 and n[0] - 1 <= 9


def test_a_trace_that_never_lands_within_a_metre_stops_when_the_bracket_closes():
    """LOWTRAN prints its ranges to 1 m; a trace quantised coarser (5 m steps) never ends within 1 m of the range:
    the solve stops once the bracket is below 1e-7 deg (about 25 traces from a 1 deg bracket), not at its 60-step
    cap, and says how far the ray ends from the target."""
    n = [0]

    def traced(z):
        n[0] += 1
        return 5.0 * math.floor(_straight_range(0.0, 5e3, z + 0.1) / 5.0) + 2.5
    with pytest.raises(am.AtmosphereError, match=r"^the refracted ray to 5000 m at 20001.3 m ends [+-][1-2]\.\d m from it$"):
        am.refracted_zenith_deg(0.0, 5e3, 20001.3, traced)
    assert n[0] <= 40
