"""Where the sun is (mitsuba_ir.physics.sun, NREL SPA through pvlib) against NOAA's published solar position
equations (the NOAA Solar Calculator's: Meeus' low-precision sun, the equation of time, the hour angle and NOAA's
refraction), computed here independently; its inputs' bounds and time handling."""
import math
import time
from datetime import datetime, timedelta, timezone

import pytest

from mitsuba_ir.physics import sun as S


def _noaa(when: datetime, lat: float, lon: float) -> tuple[float, float]:
    """(apparent zenith, azimuth east of north) [deg] by NOAA's solar calculator equations (good to ~0.01 deg
    within a few centuries of 2000, refraction by its standard-atmosphere formula)."""
    u = when.astimezone(timezone.utc)
    jd = u.timestamp() / 86400.0 + 2440587.5
    t = (jd - 2451545.0) / 36525.0
    l0 = (280.46646 + t * (36000.76983 + 0.0003032 * t)) % 360.0
    m = 357.52911 + t * (35999.05029 - 0.0001537 * t)
    e = 0.016708634 - t * (0.000042037 + 0.0000001267 * t)
    mr = math.radians(m)
    c = (math.sin(mr) * (1.914602 - t * (0.004817 + 0.000014 * t)) + math.sin(2 * mr) * (0.019993 - 0.000101 * t)
         + math.sin(3 * mr) * 0.000289)
    om = math.radians(125.04 - 1934.136 * t)
    lam = math.radians(l0 + c - 0.00569 - 0.00478 * math.sin(om))
    eps0 = 23 + (26 + (21.448 - t * (46.815 + t * (0.00059 - t * 0.001813))) / 60) / 60
    eps = math.radians(eps0 + 0.00256 * math.cos(om))
    decl = math.asin(math.sin(eps) * math.sin(lam))
    y = math.tan(eps / 2) ** 2
    l0r = math.radians(l0)
    eqt = 4 * math.degrees(y * math.sin(2 * l0r) - 2 * e * math.sin(mr) + 4 * e * y * math.sin(mr) * math.cos(2 * l0r)
                           - 0.5 * y * y * math.sin(4 * l0r) - 1.25 * e * e * math.sin(2 * mr))
    minutes = u.hour * 60 + u.minute + u.second / 60
    ha = math.radians(((minutes + eqt + 4 * lon) % 1440) / 4 - 180)
    la = math.radians(lat)
    cz = math.sin(la) * math.sin(decl) + math.cos(la) * math.cos(decl) * math.cos(ha)
    zen = math.degrees(math.acos(max(-1.0, min(1.0, cz))))
    az = math.degrees(math.acos(max(-1.0, min(1.0, (math.sin(la) * cz - math.sin(decl))
                                                / (math.cos(la) * math.sin(math.radians(zen)))))))
    az = (az + 180) % 360 if ha > 0 else (540 - az) % 360
    el = 90 - zen
    te = math.tan(math.radians(el))
    if el > 85:
        r = 0.0
    elif el > 5:
        r = 58.1 / te - 0.07 / te ** 3 + 0.000086 / te ** 5
    elif el > -0.575:
        r = 1735 + el * (-518.2 + el * (103.4 + el * (-12.79 + el * 0.711)))
    else:
        r = -20.774 / te
    return zen - r / 3600, az


CASES = [("2007-07-14T12:00:00-07:00", 34.733, -120.567),  # the thesis' noon at Vandenberg
         ("2026-12-25T03:00:00+00:00", -33.87, 151.21),  # Sydney's summer afternoon
         ("2024-03-20T07:30:00+01:00", 48.14, 11.58),  # a spring morning, low sun in the east
         ("2019-06-21T21:00:00-04:00", 64.84, -147.72 + 360.0),  # Fairbanks' midsummer evening, longitude 0..360
         ("2031-10-05T16:45:00+05:30", 12.97, 77.59)]  # the tropics, afternoon


@pytest.mark.parametrize("when,lat,lon", CASES)
def test_the_sun_is_where_noaas_equations_put_it(when, lat, lon):
    """Apparent zenith and azimuth within 0.03 deg of NOAA's equations (their own accuracy ~0.01 deg and their
    refraction formula's difference from the SPA's); the azimuth within 0..360."""
    p = S.position(when, lat, lon)
    z, a = _noaa(datetime.fromisoformat(when), lat, lon)
    assert p.zenith_deg == pytest.approx(z, abs=0.03)
    assert abs((p.azimuth_deg - a + 180) % 360 - 180) < 0.03 / max(math.sin(math.radians(p.zenith_deg)), 0.1)
    assert 0 <= p.azimuth_deg < 360 and "NREL SPA" in p.source


def test_the_time_in_any_form_and_the_day_of_the_year_in_utc(monkeypatch):
    """The same instant as text with an offset, with Z, or as an aware datetime is the same sun; the day of the year
    is UTC's (a Pacific evening is the next day in UTC), also where the machine's own time zone is another; a time
    without an offset is refused; the site's altitude (thinner air: less refraction) raises a low sun's zenith."""
    a = S.position("2007-07-15T06:00:00Z", 34.733, -120.567)
    b = S.position("2007-07-14T23:00:00-07:00", 34.733, -120.567)
    c = S.position(datetime(2007, 7, 14, 23, 0, tzinfo=timezone(timedelta(hours=-7))), 34.733, -120.567)
    assert a.zenith_deg == b.zenith_deg == c.zenith_deg and a.azimuth_deg == b.azimuth_deg == c.azimuth_deg
    monkeypatch.setenv("TZ", "America/Los_Angeles")  # UTC-7 in July: 06:00 UTC on the 15th is the 14th here
    time.tzset()
    try:
        assert b.day_of_year == 196 and S.position("2007-07-14T23:00:00-07:00", 34.733, -120.567).day_of_year == 196
    finally:
        monkeypatch.delenv("TZ")
        time.tzset()
    for bad in ("2007-07-14T12:00:00", "noon"):
        with pytest.raises(ValueError, match="UTC offset"):
            S.position(bad, 34.733, -120.567)
    with pytest.raises(ValueError, match="UTC offset"):
        S.position(datetime(2007, 7, 14, 12), 34.733, -120.567)
    low = "2024-03-20T06:40:00+01:00"  # the sun ~5 deg up in Munich
    sea, high = S.position(low, 48.14, 11.58), S.position(low, 48.14, 11.58, altitude_m=3000.0)
    assert 80 < sea.zenith_deg < 89 and high.zenith_deg - sea.zenith_deg > 0.02


def test_the_sites_and_the_suns_bounds():
    """Latitude -90..90 and longitude -180..360 accepted at their ends and refused past them or when not finite;
    a SunPosition's zenith 0..180 and day 0..366 likewise."""
    t = "2007-07-14T12:00:00-07:00"
    for lat, lon in ((90.0, 0.0), (-90.0, 0.0), (0.0, -180.0), (0.0, 360.0)):
        S.position(t, lat, lon)
    for lat, lon, what in ((90.5, 0.0, "latitude"), (-90.5, 0.0, "latitude"), (math.nan, 0.0, "latitude"),
                           (0.0, -180.5, "longitude"), (0.0, 360.5, "longitude"), (0.0, math.inf, "longitude")):
        with pytest.raises(ValueError, match=what):
            S.position(t, lat, lon)
    S.SunPosition(180.0, 0.0, 366)
    S.SunPosition(0.0, 0.0, 0)
    for z, d, what in ((180.5, 1, "zenith"), (-0.5, 1, "zenith"), (10.0, 367, "day_of_year"), (10.0, -1, "day_of_year")):
        with pytest.raises(ValueError, match=what):
            S.SunPosition(z, 0.0, d)
