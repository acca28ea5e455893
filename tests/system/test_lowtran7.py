"""LOWTRAN7 run by the project (mitsuba_ir.io.lowtran7; its deck and output format in mitsuba_ir.physics.lowtran7): the shipped tables reproduced from the inputs their
README states, physical limits of the transmittance and path radiance, and the card deck's fixed columns."""
import csv
import os
import shutil
from importlib.resources import files

import numpy as np
import pytest

from mitsuba_ir.io import lowtran7 as L
from mitsuba_ir.physics.radiometry import planck

OK, WHY = L.available()
needs_lowtran = pytest.mark.skipif(not OK, reason=f"LOWTRAN7: {WHY}")
TABLES = files("mitsuba_ir.physics") / "data" / "atmosphere"
#: the thesis' engagement as the shipped tables' README states it: observer at sea level, target at 13.9 km,
#: 28.2 deg from zenith, mid-latitude summer, 760-3340 cm^-1 in 20 cm^-1 steps, thermal radiance mode
ZENITHS = (0.0, 28.4, 45.0, 90.0, 135.0, 180.0)


def _table(name):
    rows = list(csv.DictReader((TABLES / name).open()))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def _si(per_cm2_um):
    return per_cm2_um * 1e10  # W/(cm^2 sr um) -> W/(m^2 sr m)


def test_card_deck_columns_follow_lowtrans_formats():
    d = L.Deck(h1_km=0.0, h2_km=13.9, angle_deg=28.2, ihaze=4, vis_km=23.0)
    c = d.cards().splitlines()
    assert len(c) == 5 and len(c[0]) == 13 * 5 + 8 + 7 and len(c[1]) == 6 * 5 + 5 * 10
    assert len(c[2]) == 6 * 10 + 5 and len(c[3]) == 30 and c[4] == "    0"
    assert int(c[0][0:5]) == 2 and int(c[0][5:10]) == 2 and int(c[0][10:15]) == 1  # MODEL, ITYPE, IEMSCT
    assert int(c[1][0:5]) == 4 and float(c[1][30:40]) == 23.0  # IHAZE, VIS
    assert [float(c[2][i:i + 10]) for i in (0, 10, 20)] == [0.0, 13.9, 28.2]  # H1, H2, ANGLE
    assert [float(c[3][i:i + 10]) for i in (0, 10, 20)] == [760.0, 3340.0, 20.0]
    fine = L.Deck(h1_km=0.125, h2_km=13.875, angle_deg=28.125, range_km=15.768).cards().splitlines()[2]
    assert [float(fine[i:i + 10]) for i in (0, 10, 20, 30)] == [0.125, 13.875, 28.125, 15.768]  # F10.3: 3 decimals
    assert fine[:40] == "".join(f"{x:10.3f}" for x in (0.125, 13.875, 28.125, 15.768))
    # a geometry 3 decimals cannot hold keeps its decimals within the 10 columns (an explicit point: Fortran reads
    # them over F10.3's 3): a grazing zenith to 1e-7 deg, a height to 0.1 mm
    finer = L.Deck(h1_km=0.0, h2_km=0.00283461, angle_deg=89.98623456, range_km=123.4567891).cards().splitlines()[2]
    assert [finer[i:i + 10] for i in (0, 10, 20, 30)] == ["     0.000", "0.00283461", "89.9862346", "123.456789"]
    assert len(finer) == 65
    # solar scattering: cards 3A1 (IPARM IPH IDAY ISOURC) and 3A2 (PARM1 = relative azimuth, PARM2 = sun zenith)
    c = L.Deck(iemsct=2, sun_zenith_deg=19.854, relative_azimuth_deg=-86.728, iday=195).cards().splitlines()
    assert len(c) == 7 and [int(c[3][i:i + 5]) for i in (0, 5, 10, 15)] == [2, 2, 195, 0]
    assert [float(c[4][i:i + 10]) for i in (0, 10)] == [-86.728, 19.854] and len(c[4]) == 80
    # direct sun: the alternate card 3, FORMAT(3F10.3,I5,5X,F10.3,I5,F10.3): H1, H2, ANGLE, IDAY
    c = L.Deck(iemsct=3, h1_km=13.9, angle_deg=19.854, iday=195).cards().splitlines()
    assert len(c) == 5 and float(c[2][0:10]) == 13.9 and float(c[2][20:30]) == 19.854 and int(c[2][30:35]) == 195
    for bad, msg in ((dict(ihaze=7), "aerosol"), (dict(iemsct=4), "iemsct"), (dict(angle_deg=181.0), "angle"),
                     (dict(dv_cm=1.0), "dv_cm"), (dict(iemsct=2, iparm=1), "iday")):
        with pytest.raises(ValueError, match=msg):
            L.Deck(**bad).cards()


def test_the_deck_accepts_exactly_lowtrans_documented_values():
    """The aerosol models LOWTRAN7's manual lists (IHAZE 0-6 and 8-10; 7 is the user's own profile, which the
    project's deck does not write) and only those; a day of the year 1..366 with IPARM 1 (day 0 then refused), any
    0..366 with IPARM 2 (0: the mean Sun-Earth distance)."""
    for ihaze in (0, 1, 2, 3, 4, 5, 6, 8, 9, 10):
        L.Deck(ihaze=ihaze).validate()
    for ihaze in (-1, 7, 11):
        with pytest.raises(ValueError, match="aerosol"):
            L.Deck(ihaze=ihaze).validate()
    for iday in (1, 195, 366):
        L.Deck(iemsct=2, iparm=1, iday=iday).validate()
    for iday in (0, 366):
        L.Deck(iemsct=2, iparm=2, iday=iday).validate()
    for iparm, iday in ((1, 0), (1, 367), (2, -1), (2, 367)):
        with pytest.raises(ValueError, match="iday"):
            L.Deck(iemsct=2, iparm=iparm, iday=iday).validate()


def test_the_decks_bounds_each_accepted_at_its_ends_and_refused_past_them():
    """Every card value the deck checks: accepted at the ends of LOWTRAN7's range, refused just past them (the
    message naming the value)."""
    ok = [dict(iemsct=0), dict(iemsct=3, iday=1), dict(iph=0), dict(iph=2), dict(sun_zenith_deg=0.0),
          dict(sun_zenith_deg=180.0), dict(relative_azimuth_deg=-180.0), dict(relative_azimuth_deg=180.0),
          dict(model=1), dict(model=6), dict(h1_km=0.0, h2_km=100.0), dict(h1_km=100.0, h2_km=0.0),
          dict(v1_cm=1e-3, v2_cm=50000.0), dict(dv_cm=5.0), dict(angle_deg=0.0), dict(angle_deg=180.0),
          dict(range_km=0.0), dict(vis_km=0.0), dict(itype=1), dict(itype=3)]
    for kw in ok:
        L.Deck(**kw).validate()
    bad = [(dict(iemsct=-1), "iemsct"), (dict(iph=1), "iph"), (dict(sun_zenith_deg=180.5), "sun_zenith"),
           (dict(sun_zenith_deg=-0.5), "sun_zenith"), (dict(relative_azimuth_deg=-180.5), "relative_azimuth"),
           (dict(relative_azimuth_deg=180.5), "relative_azimuth"), (dict(model=0), "model"), (dict(model=7), "model"),
           (dict(h1_km=100.5), "altitudes"), (dict(h2_km=100.5), "altitudes"), (dict(h1_km=-0.5), "altitudes"),
           (dict(v1_cm=0.0), "v1_cm"), (dict(v1_cm=3340.0), "v1_cm"), (dict(v2_cm=50000.5), "v1_cm"),
           (dict(dv_cm=4.9), "dv_cm"), (dict(itype=4), "itype"), (dict(vis_km=-1.0), "vis_km"),
           (dict(range_km=-1.0), "range_km"), (dict(iparm=3), "iparm")]
    for kw, what in bad:
        with pytest.raises(ValueError, match=what):
            L.Deck(**kw).validate()


def test_the_card_images_are_the_manuals_formats_field_by_field():
    """The whole TAPE5 of three decks against the LOWTRAN7 manual's card formats, every field written here from its
    FORMAT (card 1: MODEL ITYPE IEMSCT IMULT M1-M6 MDEF IM NOPRNT, TBOUND SALB; card 2: IHAZE ISEASN IVULCN ICSTL
    ICLD IVSA, VIS WSS WHH RAINRT GNDALT; card 3: H1 H2 ANGLE RANGE BETA RO LEN; 3A1: IPARM IPH IDAY ISOURC; 3A2:
    PARM1-4 TIME PSIPO ANGLEM G; the alternate card 3 of IEMSCT 3: H1 H2 ANGLE IDAY 5X RO ISOURC ANGLEM; card 4: V1
    V2 DV; card 5: IRPT): the unused fields 0, where LOWTRAN reads their defaults."""
    def i5(*v):
        return "".join(f"{x:5d}" for x in v)

    def f10(*v):
        return "".join(f"{x:10.3f}" for x in v)

    thermal = L.Deck(h1_km=0.0, h2_km=13.9, angle_deg=28.2, range_km=0.0, ihaze=4, vis_km=23.0, model=2, iemsct=1)
    want = [i5(2, 2, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0) + f"{0.0:8.3f}{0.0:7.2f}",
            i5(4, 0, 0, 0, 0, 0) + f10(23.0, 0.0, 0.0, 0.0, 0.0),
            f10(0.0, 13.9, 28.2, 0.0, 0.0, 0.0) + i5(0),
            f10(760.0, 3340.0, 20.0), i5(0)]
    assert thermal.cards() == "\n".join(want) + "\n"
    solar = L.Deck(h1_km=13.9, angle_deg=151.8, iemsct=2, iparm=2, iph=2, iday=195, sun_zenith_deg=19.854,
                   relative_azimuth_deg=-86.728, tbound_k=290.0, salb=0.1)
    want = [i5(2, 2, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0) + f"{290.0:8.3f}{0.1:7.2f}",
            i5(4, 0, 0, 0, 0, 0) + f10(23.0, 0.0, 0.0, 0.0, 0.0),
            f10(13.9, 0.0, 151.8, 0.0, 0.0, 0.0) + i5(0),
            i5(2, 2, 195, 0), f10(-86.728, 19.854, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            f10(760.0, 3340.0, 20.0), i5(0)]
    assert solar.cards() == "\n".join(want) + "\n"
    placed = L.Deck(iemsct=2, iparm=1, iday=195, latitude_deg=34.733, longitude_west_deg=120.567, time_utc_h=19.0,
                    path_azimuth_deg=40.0)
    assert placed.cards().splitlines()[4] == f10(34.733, 120.567, 0.0, 0.0, 19.0, 40.0, 0.0, 0.0)
    direct = L.Deck(iemsct=3, h1_km=13.9, angle_deg=19.854, iday=195)
    assert direct.cards().splitlines()[2] == f10(13.9, 0.0, 19.854) + i5(195) + " " * 5 + f10(0.0) + i5(0) + f10(0.0)


@needs_lowtran
@pytest.mark.slow
@pytest.mark.skipif(shutil.which("gfortran") is None, reason="no gfortran")
def test_a_fresh_build_is_whole_and_runs_as_the_cached_one(tmp_path, monkeypatch):
    """Building LOWTRAN7 where none is (as on a new machine; the suite otherwise uses the cached build): the
    program appears at once under its name, no temporary is left beside it, and it gives the cached build's
    numbers for the thesis' engagement to the last printed digit."""
    deck = L.Deck(h1_km=0.0, h2_km=13.9, angle_deg=28.2, ihaze=4, vis_km=23.0)
    cached = L.run(deck)
    exe = tmp_path / "bin" / "mirlt7"
    monkeypatch.setattr(L, "executable", lambda: exe)
    assert L.build() == exe and os.access(exe, os.X_OK)
    assert [p.name for p in exe.parent.iterdir()] == ["mirlt7"]
    fresh = L.run(deck)
    for k, v in cached.items():
        np.testing.assert_array_equal(np.asarray(fresh[k]), np.asarray(v), err_msg=k)


@needs_lowtran
@pytest.mark.parametrize("tag,ihaze,vis", [("ihaze4_vis23", 4, 23.0), ("ihaze0_noaerosol", 0, 0.0)])
def test_the_shipped_tables_are_reproduced(tag, ihaze, vis):
    """Every shipped path (observer -> target, observer -> space, the six incident directions at the target) from
    its stated inputs: transmittance and path radiance at every wavenumber within 1e-3 (measured: 5e-7)."""
    kw = dict(ihaze=ihaze, vis_km=vis)
    for name, deck in ((f"obs_to_target_{tag}.csv", L.Deck(h1_km=0.0, h2_km=13.9, angle_deg=28.2, itype=2, **kw)),
                       (f"obs_to_space_{tag}.csv", L.Deck(h1_km=0.0, angle_deg=28.2, itype=3, **kw))):
        ref, got = _table(name), L.run(deck)
        assert np.array_equal(got["wavenumber_cm"][::-1], ref["wavenumber_cm-1"])  # ours: increasing wavelength
        np.testing.assert_allclose(got["transmittance"][::-1], ref["transmittance"], rtol=1e-3, atol=1e-6)
        np.testing.assert_allclose(got["path_radiance"][::-1], _si(ref["path_radiance_W_cm-2_sr-1_um-1"]),
                                   rtol=1e-3)
    inc = _table(f"target_incident_{tag}.csv")
    for z in ZENITHS:
        got = L.run(L.Deck(h1_km=13.9, angle_deg=z, itype=3, **kw))
        np.testing.assert_allclose(got["path_radiance"][::-1], _si(inc[f"L_zen{z:05.1f}deg_W_cm-2_sr-1_um-1"]),
                                   rtol=1e-3, err_msg=f"zenith {z}")
        np.testing.assert_allclose(got["transmittance"][::-1], inc[f"T_zen{z:05.1f}deg"], rtol=1e-3, atol=1e-6)


@needs_lowtran
def test_horizontal_paths_obey_the_physical_limits():
    """Horizontal sea-level paths (mid-latitude summer: one isothermal layer at 294.2 K): the transmittance tends to
    1 as the range tends to 0 (by the band model's curve of growth) and falls with range at every wavenumber; the path radiance of an isothermal path is
    (1 - tau) B(T_air) (Kirchhoff), at every range, and B(T_air) where the path is opaque."""
    ranges = (0.001, 0.01, 0.5, 2.0, 8.0, 32.0, 100.0)
    runs = [L.run(L.Deck(itype=1, h1_km=0.0, range_km=r, ihaze=0, vis_km=0.0)) for r in ranges]
    taus = [r["transmittance"] for r in runs]
    assert all(np.all(b <= a + 1e-6) for a, b in zip(taus, taus[1:]))
    # towards 0 km the absorptance vanishes between the weak-line (linear in range) and the strong-line (square
    # root) laws of a band model: from 10 m to 1 m it falls by 10x to sqrt(10)x (measured: median ratio 0.31)
    a1, a10 = 1 - taus[0], 1 - taus[1]
    ratio = a1[a10 > 1e-3] / a10[a10 > 1e-3]
    assert np.median(taus[0]) > 0.98 and 0.1 <= np.median(ratio) <= 1.1 / np.sqrt(10) and np.all(a1 <= a10 + 1e-6)
    lam = runs[0]["wavelength_m"]
    B = planck(lam, 294.2)
    for r, run in zip(ranges, runs):
        emitting = (1 - run["transmittance"]) > 0.05
        np.testing.assert_allclose(run["path_radiance"][emitting], ((1 - run["transmittance"]) * B)[emitting],
                                   rtol=0.03, err_msg=f"range {r} km")
    opaque = taus[-1] < 1e-4
    assert opaque.sum() >= 10
    np.testing.assert_allclose(runs[-1]["path_radiance"][opaque], B[opaque], rtol=0.01)
    aerosol = L.run(L.Deck(itype=1, h1_km=0.0, range_km=8.0, ihaze=4, vis_km=23.0))["transmittance"]
    assert np.all(aerosol <= taus[4] + 1e-6) and np.mean(taus[4] - aerosol) > 0.05  # maritime haze: less light


def _on_the_line(h0_m, range_m, elevation_deg):
    """The altitude [m] of the point ``range_m`` along the straight line leaving ``h0_m`` at ``elevation_deg``
    (spherical Earth, the law of cosines): the target of a near-horizontal engagement."""
    from mitsuba_ir.physics.atmosphere import EARTH_RADIUS_M as RE
    r0 = RE + h0_m
    return float(np.sqrt(r0 ** 2 + range_m ** 2 + 2 * r0 * range_m * np.sin(np.radians(elevation_deg))) - RE)


def _band_means(lam, values):
    return [float(np.mean(np.interp(np.linspace(lo, hi, 801), lam, values))) for lo, hi in ((3.4e-6, 4.2e-6),
                                                                                           (8.5e-6, 12e-6))]


@needs_lowtran
def test_a_grazing_engagement_given_its_range_is_the_horizontal_path(tmp_path):
    """A target 5 km away, 0.01 deg above the observer's horizon (2.83 m up): given its range, the engagement looks
    along the refracted ray that reaches it, and its band transmittance is that of the 5 km horizontal path at the
    mean altitude within 0.5 %, its path radiance within 1 % (the altitude changes by 2.8 m: an independent LOWTRAN
    geometry, ITYPE 1; measured 0.05 % / 0.33 % and 0.64 % / 0.10 %, MWIR / LWIR). The straight line's zenith angle given as the apparent one (what ``--range-m`` did before)
    sends LOWTRAN's refracted ray 5.575 km and the transmittance comes out >= 5 % low in both bands."""
    from mitsuba_ir.physics import atmosphere as am
    h1 = _on_the_line(0.0, 5e3, 0.01)
    run = lambda d: L.cached_run(d, tmp_path)  # noqa: E731
    got = am.for_engagement(target_altitude_m=h1, range_m=5e3, run=run)
    flat = L.run(L.Deck(itype=1, h1_km=h1 / 2e3, range_km=5.0, iemsct=1))
    lam = flat["wavelength_m"]
    for q, ref, tol in ((got.tau, flat["transmittance"], 5e-3), (got.path_target, flat["path_radiance"], 1e-2)):
        np.testing.assert_allclose(_band_means(got.wavelength_m, q), _band_means(lam, ref), rtol=tol)
    straight = am.line_of_sight_zenith_deg(0.0, h1, 5e3)
    old = am.for_engagement(target_altitude_m=h1, zenith_deg=straight, run=run)
    assert all(o < 0.95 * r for o, r in zip(_band_means(old.wavelength_m, old.tau), _band_means(lam, flat["transmittance"])))
    assert any(n.startswith("line of sight: the refracted ray reaching the target 5000 m") for n in got.notes)


@needs_lowtran
@pytest.mark.parametrize("h0_m", [0.0, 3000.0])
def test_the_refracted_line_of_sight_ends_at_the_target_range(tmp_path, h0_m):
    """From grazing (0.01 deg) to 5 deg above the horizon, 5 to 40 km: LOWTRAN's ray traced from the solved apparent
    zenith angle ends at the target's altitude within 1 m of its range; it leaves above the straight line (refraction
    bends it down; or up to 0.02 deg below it where LOWTRAN's single-precision trace of a short steep path falls
    short of the chord), by no more than the whole atmosphere's bending of a horizontal ray (0.6 deg), and by less
    than 0.05 deg once the path is 5 deg up. The straight line's zenith traced as the apparent one overshoots a
    grazing 5 km path by more than 5 %."""
    from mitsuba_ir.physics import atmosphere as am

    def traced(z):
        return 1e3 * float(L.cached_run(L.Deck(itype=2, iemsct=0, h1_km=h0_m / 1e3, h2_km=h1 / 1e3, angle_deg=z),
                                        tmp_path)["range_km"])
    for range_m in (5e3, 20e3, 40e3):
        for el in (0.01, 0.1, 1.0, 5.0):
            h1 = _on_the_line(h0_m, range_m, el)
            z = am.refracted_zenith_deg(h0_m, h1, range_m, traced)
            straight = am.line_of_sight_zenith_deg(h0_m, h1, range_m)
            assert abs(traced(z) - range_m) <= 1.0, (range_m, el)
            assert -0.02 <= straight - z <= 0.6, (range_m, el, straight - z)
            if el >= 5.0:
                assert straight - z < 0.05
    h1 = _on_the_line(h0_m, 5e3, 0.01)
    assert traced(am.line_of_sight_zenith_deg(h0_m, h1, 5e3)) > 1.05 * 5e3


def test_without_a_build_the_error_says_what_to_run(tmp_path, monkeypatch):
    monkeypatch.setenv("MITSUBA_IR_CACHE", str(tmp_path))
    ok, why = L.available()
    assert not ok and "--build" in why
    with pytest.raises(L.Lowtran7Error, match="--build"):
        L.run(L.Deck())


@needs_lowtran
@pytest.mark.parametrize("aerosol,shipped", [("maritime", "maritime23"), ("none", "none")])
def test_for_engagement_at_the_thesis_geometry_is_the_shipped_atmosphere(tmp_path, monkeypatch, aerosol, shipped):
    """for_engagement with the thesis' stated engagement equals the shipped tables the renders use (all
    four quantities, 5e-6); its runs are cached by their decks: a second call runs no LOWTRAN, another visibility
    is another run (another key in ``source``)."""
    from mitsuba_ir.physics import atmosphere as am

    a = L.engagement(aerosol=aerosol, cache=tmp_path)
    ref = am.default(shipped)
    np.testing.assert_allclose(a.wavelength_m, ref.wavelength_m, rtol=1e-6)
    for name in ("tau", "path_target", "path_space", "incident"):
        np.testing.assert_allclose(getattr(a, name), getattr(ref, name), rtol=5e-6, atol=1e-12, err_msg=name)
    assert a.incident_zenith_deg == ref.incident_zenith_deg and "lowtran7" in a.source
    assert len(list(tmp_path.glob("*.npz"))) == 8  # two paths + six incident directions

    def no_run(deck):
        raise AssertionError("LOWTRAN ran although its result is cached")

    monkeypatch.setattr(L, "run", no_run)
    again = L.engagement(aerosol=aerosol, cache=tmp_path)
    assert again.source == a.source and np.array_equal(again.tau, a.tau)
    if aerosol == "maritime":
        monkeypatch.undo()
        hazy = L.engagement(aerosol=aerosol, visibility_m=5e3, cache=tmp_path)
        assert hazy.source != a.source and hazy.band_mean("tau", 3.4e-6, 4.2e-6) < a.band_mean("tau", 3.4e-6, 4.2e-6)
    with pytest.raises(am.AtmosphereError, match="aerosol must be one of"):
        L.engagement(aerosol="volcanic")
    with pytest.raises(am.AtmosphereError, match="target_altitude_m"):
        L.engagement(observer_altitude_m=5e3, target_altitude_m=1e3)


def test_cli_choices_are_the_physics_names():
    from mitsuba_ir.cli.choices import Aerosol, Model
    from mitsuba_ir.physics import atmosphere as am

    assert [a.value for a in Aerosol] == list(am.AEROSOLS) and [m.value for m in Model] == list(am.MODELS)


@needs_lowtran
@pytest.mark.slow
def test_atmosphere_command_writes_the_engagement_as_cf_netcdf(tmp_path):
    import os
    import subprocess

    import xarray as xr

    from mitsuba_ir.physics import atmosphere as am
    from tests._cf import cf_problems
    from tests._cli import EXE as exe
    out = tmp_path / "new" / "a.nc"
    p = subprocess.run([str(exe), "-q", "atmosphere", "-o", str(out), "--no-sun"], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert "band-mean transmittance: 0.618 (3.4-4.2 um), 0.617 (8.5-12 um)" in p.stdout  # the shipped README's
    ds = xr.open_dataset(out)
    assert cf_problems(ds) == []
    ref = am.default("maritime23")
    np.testing.assert_allclose(ds["transmittance"].values, ref.tau, rtol=5e-6, atol=1e-12)
    np.testing.assert_allclose(ds["sky_radiance"].values, ref.incident, rtol=5e-6, atol=1e-12)
    assert ds["wavelength"].attrs["units"] == "m" and ds.attrs["input_aerosol"] == "maritime"
    assert not np.any(ds["solar_irradiance"].values) and ds["solar_irradiance"].attrs["units"] == "W m-2 m-1"
    assert (out.with_suffix(".png")).stat().st_size > 10_000
    # the default: the thesis' stated noon; the sun adds to the sky, not to the transmittance (LOWTRAN's IEMSCT 2
    # paths differ only where the line of sight is opaque: two wavenumbers with tau < 1e-5)
    noon = tmp_path / "noon.nc"
    p = subprocess.run([str(exe), "-q", "atmosphere", "-o", str(noon)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "sun: zenith 19.85 deg, azimuth 126.73 deg" in p.stdout.replace("\n", " ")
    dn = xr.open_dataset(noon)
    assert cf_problems(dn) == []
    np.testing.assert_allclose(dn["transmittance"].values, ref.tau, atol=1e-5)
    assert np.all(dn["sky_radiance"].values >= ref.incident * (1 - 1e-6)) and np.all(dn["solar_irradiance"] >= 0)
    lam = dn["wavelength"].values
    band = (lam > 3.4e-6) & (lam < 4.2e-6)
    assert np.all(dn["solar_irradiance"].values[band] > 0) and dn.attrs["sun_day_of_year"] == 195
    for bad in (["--no-sun", "--sun-zenith-deg", "30"], ["--datetime", "2007-07-14T12:00"],
                ["--range-m", "5000"], ["--zenith-deg", "20", "--elevation-deg", "50"]):
        p = subprocess.run([str(exe), "atmosphere", "-o", str(tmp_path / "x.nc"), *bad], capture_output=True,
                           text=True, timeout=60)
        assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, (bad, p.stderr)
    assert not (tmp_path / "x.nc").exists()
    p = subprocess.run([str(exe), "atmosphere", "-o", str(tmp_path / "b.nc"), "--aerosol", "volcanic"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "Invalid value for '--aerosol'" in p.stderr
    env = {**os.environ, "MITSUBA_IR_CACHE": str(tmp_path / "empty")}
    p = subprocess.run([str(exe), "atmosphere", "-o", str(tmp_path / "c.nc")], capture_output=True, text=True,
                       timeout=60, env=env)
    assert p.returncode == 2 and "--build" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "c.nc").exists()


@needs_lowtran
def test_the_sun_outside_the_atmosphere_is_lowtrans_solar_constant():
    """Direct solar irradiance just below LOWTRAN's top (99 km) equals the extraterrestrial one (1e-4) and, over
    all wavelengths LOWTRAN knows (0.2-2000 um), the solar constant: 1361 W/m^2 (Kopp and Lean 2011) within 2 %
    at the mean Sun-Earth distance; January's perihelion and July's aphelion differ by ((1 + e)/(1 - e))^2 with the
    orbit's eccentricity e = 0.0167 (1.069)."""
    runs = {d: L.run(L.Deck(iemsct=3, h1_km=99.0, angle_deg=30.0, iday=d, v1_cm=5.0, v2_cm=50000.0, dv_cm=5.0))
            for d in (0, 3, 185)}
    total = {d: np.trapezoid(r["solar_irradiance"], r["wavelength_m"]) for d, r in runs.items()}
    for r in runs.values():
        assert r["sun_visible"]
        np.testing.assert_allclose(r["solar_irradiance"], r["solar_irradiance_toa"], rtol=1e-4, atol=1e-3)
    assert abs(total[0] / 1361.0 - 1) < 0.02, total
    e = 0.0167
    assert abs(total[3] / total[185] / ((1 + e) / (1 - e)) ** 2 - 1) < 3e-3


@needs_lowtran
def test_no_sun_below_the_horizon_and_solar_scattering_adds_to_the_thermal_path():
    """At 13.9 km the geometric horizon is 93.8 deg from the zenith: the sun at 93 deg still reaches the target
    (through a long grazing path, less than at 60 deg), at 95 and 120 deg it does not, although LOWTRAN traces
    those paths into the ground and prints a transmitted irradiance. Single scattering of a sun below the horizon
    is 0; of the sun above it, > 0 where the path transmits, while the thermal part stays IEMSCT 1's (2e-5)."""
    from mitsuba_ir.physics import atmosphere as am

    assert abs(am.horizon_zenith_deg(13.9e3) - 93.78) < 0.01
    e = {z: L.run(L.Deck(iemsct=3, h1_km=13.9, angle_deg=z, iday=195)) for z in (60.0, 93.0, 95.0, 120.0)}
    assert e[60.0]["sun_visible"] and e[93.0]["sun_visible"]
    assert 0 < np.trapezoid(e[93.0]["solar_irradiance"]) < np.trapezoid(e[60.0]["solar_irradiance"])
    for z in (95.0, 120.0):
        assert not e[z]["sun_visible"] and not np.any(e[z]["solar_irradiance"])
    path = dict(itype=2, h1_km=0.0, h2_km=13.9, angle_deg=28.2)
    thermal = L.run(L.Deck(iemsct=1, **path))
    day = L.run(L.Deck(iemsct=2, sun_zenith_deg=19.85, relative_azimuth_deg=86.7, iday=195, **path))
    night = L.run(L.Deck(iemsct=2, sun_zenith_deg=120.0, relative_azimuth_deg=86.7, iday=195, **path))
    np.testing.assert_allclose(day["path_radiance"], thermal["path_radiance"], rtol=2e-5)  # single precision
    assert not np.any(night["solar_path_radiance"])
    clear = thermal["transmittance"] > 0.3
    assert np.all(day["solar_path_radiance"][clear] > 0)
    # its size: in daylight the scattered sun outshines the path's thermal emission at the band's short end (< 3.6
    # um), and stays far below the sun's own radiance scale E_TOA / pi (a thin scattering path)
    short = clear & (thermal["wavelength_m"] < 3.6e-6)
    assert np.max(day["solar_path_radiance"][short] / thermal["path_radiance"][short]) > 1.0
    toa = e[60.0]["solar_irradiance_toa"]
    assert np.all(day["solar_path_radiance"][clear] < 0.1 * toa[clear] / np.pi)


@needs_lowtran
def test_the_suns_position_agrees_with_lowtrans_own_ephemeris():
    """NREL SPA (pvlib) against LOWTRAN7's SUBSOL, which places the sun itself from place and time (IPARM 1): the
    thesis' noon at Vandenberg AFB (19:00 UTC) seen along three lines of sight. Solar zenith and the sun's
    azimuth relative to each path agree within 0.2 deg (measured: 0.09 and 0.07 deg; SUBSOL is the cruder), and the
    single-scattered radiance of the two decks within 1 % wherever the path transmits > 10 %."""
    import re

    from mitsuba_ir.physics import sun as S

    s = S.thesis_noon()
    assert s.day_of_year == 195 and 19.0 < s.zenith_deg < 21.0 and 120 < s.azimuth_deg < 135
    for los in (40.0, 200.0, 300.0):
        path = dict(itype=2, h1_km=0.0, h2_km=13.9, angle_deg=28.2, iemsct=2, iday=195)
        own = L.run(L.Deck(iparm=1, latitude_deg=34.733, longitude_west_deg=120.567, time_utc_h=19.0,
                           path_azimuth_deg=los, **path))
        row = re.search(r"POINT  ALT .*?\n\s*\n\s+1\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)", own["listing"], re.S)
        zen, rel = float(row.group(3)), float(row.group(5))
        assert abs(zen - s.zenith_deg) < 0.2 and abs(((los + rel - s.azimuth_deg + 180) % 360) - 180) < 0.2, (zen, rel)
        ours = L.run(L.Deck(sun_zenith_deg=s.zenith_deg, relative_azimuth_deg=(s.azimuth_deg - los + 180) % 360 - 180,
                            **path))
        m = ours["transmittance"] > 0.1  # (where opaque, 0.09 deg of zenith angle is a larger fraction)
        assert m.sum() > 50
        np.testing.assert_allclose(own["solar_path_radiance"][m], ours["solar_path_radiance"][m], rtol=0.01)


@needs_lowtran
def test_for_engagement_with_the_sun_keeps_its_solar_parts_apart(tmp_path):
    """The thesis' noon: the path radiances and the sky are the thermal ones (the no-sun engagement, 1e-6) plus
    their solar parts, which are >= 0 (5e-4: an IEMSCT 2 run's thermal part is IEMSCT 1's within 2e-4, measured); the direct sun is the IEMSCT 3 run's; at night (02:00 PDT) every solar term
    is 0 and the atmosphere equals the no-sun one; removing the solar scattering gives the thermal atmosphere."""
    from mitsuba_ir.physics import sun as S

    noon = L.engagement(sun=S.thesis_noon(), cache=tmp_path)
    none = L.engagement(cache=tmp_path)
    for tot, part, ref in (("path_target", "solar_path_target", "path_target"),
                           ("path_space", "solar_path_space", "path_space"), ("incident", "solar_incident", "incident")):
        assert np.all(getattr(noon, part) >= 0) and np.any(getattr(noon, part) > 0)
        np.testing.assert_allclose(getattr(noon, tot) - getattr(noon, part), getattr(none, ref), rtol=5e-4,
                                   atol=1e-9, err_msg=tot)
    np.testing.assert_allclose(noon.tau, none.tau, atol=1e-5)  # (IEMSCT 2 differs only where opaque)
    thermal = noon.without_solar_scattering()
    np.testing.assert_allclose(thermal.path_space, none.path_space, rtol=2e-5, atol=1e-9)
    s = S.thesis_noon()
    direct = L.run(L.Deck(iemsct=3, h1_km=13.9, angle_deg=s.zenith_deg, iday=195))
    np.testing.assert_allclose(noon.solar_irradiance, direct["solar_irradiance"], rtol=1e-6)
    assert noon.sunlit and not none.sunlit
    night = L.engagement(sun=S.position("2007-07-14T02:00:00-07:00", *S.THESIS_SITE), cache=tmp_path)
    assert not night.sunlit and not np.any(night.solar_path_target) and not np.any(night.solar_incident)
    np.testing.assert_allclose(night.path_target, none.path_target, rtol=2e-5)


@needs_lowtran
@pytest.mark.slow
def test_atmosphere_command_writes_the_engagements_scenes(tmp_path):
    """``--scene-dir``: the DETEC scenes seen along this engagement's line of sight, with its tables (the scene's
    atmosphere reads back as the command's netCDF, 1e-6) and, in daylight, its sun; an existing scene folder is not
    overwritten (exit 2, the scenes unchanged); with --no-sun the scenes hold no sun."""
    import subprocess

    import xarray as xr

    from mitsuba_ir.render.core import scene_atmosphere
    from mitsuba_ir.scene.info import scene_info
    from tests._cli import EXE as exe
    args = ["-q", "atmosphere", "-o", str(tmp_path / "a.nc"), "--sun-zenith-deg", "30", "--sun-azimuth-deg", "100",
            "--scene-dir", str(tmp_path / "s")]
    p = subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    xml = tmp_path / "s" / "detec_mwir.xml"
    assert 'type="directional"' in xml.read_text() and "(sun: yes)" in p.stdout
    info = scene_info(xml)
    atm = scene_atmosphere(info)
    ds = xr.open_dataset(tmp_path / "a.nc")
    np.testing.assert_allclose(atm.path_space, ds["path_radiance_space"].values, rtol=1e-6)
    assert info.has_sun and "zenith 30.000" in atm.source and abs(info.range_m - 15.77e3) < 20
    before, nc = xml.read_text(), (tmp_path / "a.nc").stat().st_mtime_ns
    p = subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and "not replacing" in p.stderr and xml.read_text() == before
    assert (tmp_path / "a.nc").stat().st_mtime_ns == nc  # refused before any work
    p = subprocess.run([str(exe), "-q", "atmosphere", "-o", str(tmp_path / "b.nc"), "--no-sun", "--scene-dir",
                        str(tmp_path / "n")], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and 'type="directional"' not in (tmp_path / "n" / "detec_lwir.xml").read_text()
