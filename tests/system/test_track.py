"""The atmosphere of every frame of a moving engagement (mitsuba_ir.io.track, ``atmosphere --trajectory``): each
frame's own LOWTRAN7 paths (a still engagement runs once and is the direct run), the transmittance falling as a
target recedes along a fixed line of sight, the track's CF netCDF with the geometry per frame on ``time``, and the
command's refusals."""
import subprocess

import numpy as np
import pytest

from mitsuba_ir.config.scenario import BANDS, DEFAULT
from mitsuba_ir.io import lowtran7 as L
from mitsuba_ir.io import track
from mitsuba_ir.physics.trajectory import Trajectory

OK, WHY = L.available()


def _mean_over(lam, values, band):
    """The mean of spectral ``values`` on ``lam`` over ``band`` (801 points, linear interpolation)."""
    return float(np.mean(np.interp(np.linspace(band.lo_m, band.hi_m, 801), lam, values)))
pytestmark = pytest.mark.skipif(not OK, reason=f"LOWTRAN7: {WHY}")


def test_a_still_engagement_runs_once_and_is_the_direct_run(tmp_path, monkeypatch):
    """Every frame of a still trajectory shares one atmosphere, and it is the engagement's own (range given) to
    the last digit."""
    calls = []
    real = track.engagement
    monkeypatch.setattr(track, "engagement", lambda *a, **k: calls.append(k) or real(*a, **k))
    tr = Trajectory.linear(0.0, range_m=DEFAULT.slant_range_m, aspect_deg=DEFAULT.elevation_deg,
                           target_altitude_m=DEFAULT.target_altitude_m, los_azimuth_deg=DEFAULT.los_azimuth_deg)
    atms = track.frame_atmospheres(tr.geometry(np.linspace(0, 1, 5)), DEFAULT, cache=tmp_path)
    assert len(calls) == 1 and all(a is atms[0] for a in atms)
    direct = L.engagement(tmp_path, observer_altitude_m=0.0, target_altitude_m=DEFAULT.target_altitude_m,
                          range_m=round(DEFAULT.slant_range_m, 3))
    np.testing.assert_array_equal(atms[0].tau, direct.tau)
    np.testing.assert_array_equal(atms[0].path_target, direct.path_target)


def test_a_receding_target_loses_transmittance_frame_by_frame(tmp_path):
    """A target receding along a fixed line of sight (10 deg up, 10 -> 30 km): each frame's band transmittance
    falls and its path radiance rises with the range (a longer path through the same air, frame by frame); each
    frame is the direct engagement run at its range (checked at three frames); the track's netCDF carries the
    geometry per frame on ``time`` and the band means of each frame, CF-clean and finite."""
    import xarray as xr

    from tests._cf import cf_problems
    s = np.sin(np.radians(10.0))
    tr = Trajectory.linear(20.0, range_m=(10e3, 30e3), target_altitude_m=(10e3 * s, 30e3 * s), aspect_deg=10.0)
    g = tr.geometry(np.linspace(2.0, 20.0, 10))
    atms = track.frame_atmospheres(g, DEFAULT)
    for b in BANDS.values():
        tau = [track.band_mean(a, "tau", b) for a in atms]
        path = [track.band_mean(a, "path_target", b) for a in atms]
        assert np.all(np.diff(tau) < 0) and np.all(np.diff(path) > 0), b.name
    for i in (0, 4, 9):
        direct = L.engagement(None, observer_altitude_m=0.0, target_altitude_m=round(g.target_altitude_m[i], 4),
                              range_m=round(g.range_m[i], 3))
        np.testing.assert_array_equal(atms[i].tau, direct.tau)
    out = track.write(g, atms, tmp_path / "t.nc", tr.source)
    ds = xr.open_dataset(out)
    assert cf_problems(ds) == []
    for name in ("range_m", "elevation_deg", "aspect_deg", "los_azimuth_deg", "target_altitude_m"):
        assert ds[name].dims == ("time",)
        np.testing.assert_allclose(ds[name].values, getattr(g, name), rtol=1e-12)
    np.testing.assert_allclose(ds["elevation_deg"].values, 10.0, atol=1e-6)
    np.testing.assert_allclose(ds["transmittance"].values[4], atms[4].tau)
    np.testing.assert_allclose(ds["transmittance_mwir"].values, [track.band_mean(a, "tau", BANDS["mwir"])
                                                                for a in atms])
    assert all(np.all(np.isfinite(ds[v].values)) for v in ds.data_vars) and ds.attrs["trajectory"] == tr.source


@pytest.mark.slow
def test_atmosphere_trajectory_command_writes_the_track_and_refuses_what_it_replaces(tmp_path):
    """``atmosphere --trajectory T.yaml --frames 6``: the track's netCDF and figure; the geometry options it
    replaces, a spec's unknown key and a missing CSV each refused in one line (exit 2) with nothing written."""
    import xarray as xr

    from tests._cli import EXE as exe
    spec = tmp_path / "t.yaml"
    spec.write_text("range_m: [20000, 12000]\ntarget_altitude_m: [3000, 4000]\naspect_deg: [30, 50]\nduration_s: 12\n")
    p = subprocess.run([str(exe), "atmosphere", "--trajectory", str(spec), "--frames", "6", "--no-sun", "-o",
                        str(tmp_path / "t.nc")], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "6 frames over 2..12 s: range 18667 -> 12000 m" in p.stdout.replace("\n", " ")
    ds = xr.open_dataset(tmp_path / "t.nc")
    assert ds.sizes["time"] == 6 and (tmp_path / "t.png").stat().st_size > 10_000
    np.testing.assert_allclose(ds["aspect_deg"].values, 30 + 20 * np.arange(1, 7) / 6, atol=1e-4)
    (tmp_path / "bad.yaml").write_text("range_m: [20000, 12000]\nduration: 12\n")
    (tmp_path / "nofile.yaml").write_text("file: nothere.csv\n")
    for extra, needle in ((["--trajectory", str(spec), "--range-m", "9000"], "drop --range-m"),
                          (["--trajectory", str(spec), "--target-altitude-m", "5000"], "drop --target-altitude-m"),
                          (["--trajectory", str(tmp_path / "bad.yaml")], "unknown key 'duration'"),
                          (["--trajectory", str(tmp_path / "nofile.yaml")], "does not exist")):
        p = subprocess.run([str(exe), "atmosphere", "-o", str(tmp_path / "x.nc"), "--no-sun", *extra],
                           capture_output=True, text=True, timeout=120)
        lines = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(lines) == 1 and needle in lines[0], (extra, p.stderr)
        assert not (tmp_path / "x.nc").exists() and not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("sunlit", [False, True])
def test_the_sky_grid_holds_the_direct_runs_within_its_tolerance(sunlit):
    """The sky at the target interpolated on the altitude grid, at altitudes the grid was not chosen on (0.6 to
    12.9 km, the tropopause's fast-changing horizontal sky included): every zenith angle's radiance and the direct
    sun, averaged over each of a band's 16 bins, within 0.5 % of LOWTRAN run at that altitude, with at most 40 sky
    runs for the six (nodes and midpoints); with no tolerance left the grid runs the altitude itself (equal to the
    direct run)."""
    from mitsuba_ir.physics.atmosphere import sky_at_target
    from mitsuba_ir.physics.sun import thesis_noon
    sun = thesis_noon() if sunlit else None
    grid = track.SkyGrid(DEFAULT, sun)  # LOWTRAN's own run cache: the runs are the same every time
    for h in (612.5, 2345.6, 8765.4, 11777.0, 11911.0, 12940.0):
        got = grid.at(h)
        ref = sky_at_target(h, sun=sun, run=L.cached_run)
        lam = ref["wavelength_m"]
        pairs = list(zip(got["incident"], ref["incident"]))
        if sunlit:
            pairs.append((got["solar_irradiance"], ref["solar_irradiance"]))
        for a, b in pairs:
            for band in BANDS.values():  # each band's 16 bins (the default render's), the 0.5 %
                edges = np.linspace(band.lo_m, band.hi_m, 17)
                for lo, hi in zip(edges[:-1], edges[1:]):
                    x = np.linspace(lo, hi, 101)
                    r = np.mean(np.interp(x, lam, b))
                    assert abs(np.mean(np.interp(x, lam, a)) - r) <= 0.005 * r, (h, band.name, lo)
        assert got["notes"] and got["notes"][0].startswith("sky at the target: linear between LOWTRAN runs at")
    assert grid.worst <= 0.005 and len(grid._runs) <= 40
    strict = track.SkyGrid(DEFAULT, sun)
    track.SKY_TOLERANCE, keep = 0.0, track.SKY_TOLERANCE
    try:
        got = strict.at(2345.6)
    finally:
        track.SKY_TOLERANCE = keep
    ref = sky_at_target(2345.6, sun=sun, run=L.cached_run)
    np.testing.assert_array_equal(got["incident"], ref["incident"])
    assert got["notes"] == ()


def test_every_frame_is_the_engagement_of_its_own_conditions(tmp_path, monkeypatch):
    """Two frames in a non-default atmosphere (tropical, rural 5 km), with a sun, from an observer 500.5 m up on a
    fractional line-of-sight azimuth: each frame's lines of sight are the engagement's own direct run with those
    conditions (to the last digit, its runs in the given cache); the sky from the grid names its nodes around the
    target's altitude; without the grid, the sky too is the direct run's. The dataset's attributes and names."""
    import dataclasses

    import xarray as xr

    from mitsuba_ir.physics.sun import SunPosition
    sc = dataclasses.replace(DEFAULT, model_atmosphere="tropical", aerosol="rural", visibility_m=5e3)
    sun = SunPosition(35.0, 150.0, 200)
    tr = Trajectory.linear(4.0, range_m=(20e3, 18e3), aspect_deg=(30.0, 35.0), target_altitude_m=(4321.0, 4390.0),
                           observer_altitude_m=500.5, los_azimuth_deg=40.1234)
    g = tr.geometry([2.0, 4.0])
    caches = []
    real = L.cached_run

    def spy(deck, cache=None):
        caches.append(cache)
        return real(deck, cache)
    monkeypatch.setattr(L, "cached_run", spy)
    monkeypatch.setattr(track, "cached_run", spy)
    atms = track.frame_atmospheres(g, sc, sun, cache=tmp_path)
    flat = track.frame_atmospheres(g, sc, sun, cache=tmp_path, sky_grid=False)
    assert len(caches) > 20 and set(caches) == {tmp_path}  # every run, the sky grid's too, in the given cache
    for i, (a, b) in enumerate(zip(atms, flat)):
        d = L.engagement(tmp_path, observer_altitude_m=500.5, target_altitude_m=round(g.target_altitude_m[i], 4),
                         range_m=round(g.range_m[i], 3), los_azimuth_deg=40.123, model="tropical", aerosol="rural",
                         visibility_m=5e3, sun=sun)
        np.testing.assert_array_equal(a.tau, d.tau)
        np.testing.assert_array_equal(a.path_target, d.path_target)
        np.testing.assert_array_equal(b.incident, d.incident)
        np.testing.assert_array_equal(b.solar_irradiance, d.solar_irradiance)
        for band in BANDS.values():  # the grid's sky and sun, band means within 0.5 % of the direct run's
            want = _mean_over(d.wavelength_m, d.solar_irradiance, band)
            assert want > 0 and _mean_over(a.wavelength_m, a.solar_irradiance, band) == pytest.approx(want,
                                                                                                          rel=5e-3)
            for j in range(len(d.incident)):
                want = _mean_over(d.wavelength_m, d.incident[j], band)
                assert _mean_over(a.wavelength_m, a.incident[j], band) == pytest.approx(want, rel=5e-3)
        assert "observer 500.5 m" in a.source and "(line of sight 40.123) day 200" in a.source
        assert "lowtran7 tropical, aerosol rural 5 km" in a.source
        node = [n for n in a.notes if n.startswith("sky at the target: linear between LOWTRAN runs at ")]
        lo, hi = (float(x) for x in node[0].split(" runs at ")[1].split(" m ")[0].split(" and "))
        assert lo <= g.target_altitude_m[i] <= hi and hi - lo <= 200.0
        assert not any(n.startswith("sky at the target") for n in b.notes)
    ds = xr.open_dataset(track.write(g, atms, tmp_path / "c.nc"))
    assert ds.attrs["trajectory"] == "" and ds.attrs["title"] == ("mitsuba-ir engagement track: LOWTRAN7 for every "
                                                                  "frame's path")
    assert ds.attrs["atmosphere_sources"] == f"{atms[0].source} | {atms[1].source}"
    assert ds["time"].attrs == {"units": "s", "long_name": "time since the engagement's start", "axis": "T"}
    assert ds["transmittance_mwir"].attrs["long_name"] == "observer -> target transmittance, mean over 3.4-4.2 um"
    assert ds["path_radiance_target_lwir"].attrs["long_name"] == "path radiance observer -> target, mean over 8.5-12 um"
    assert not [v for v in ds.data_vars if v.startswith("solar_path")] and ds["range_m"].attrs["units"] == "m"
    np.testing.assert_array_equal(ds["sky_radiance"].values[1], atms[1].incident)
    assert track.to_dataset(g, atms).attrs["trajectory"] == ""
    with pytest.raises(ValueError, match="one atmosphere per frame: 1 for 2 frames"):
        track.to_dataset(g, atms[:1])
    assert isinstance(ds, xr.Dataset)
