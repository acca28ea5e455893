"""Parameter sweeps on Dask: determinism (distributed = serial bit for bit), resumability, failures recorded,
an external scheduler, the Dataset in plain xarray, and the CLI."""
import json
import re
import subprocess

import numpy as np
import pytest

from mitsuba_ir.analysis import sweep as S
from mitsuba_ir.report.sweep import atmosphere_comparison_figures, write_dataset
from tests._cf import cf_problems
from tests._cli import EXE

xr = pytest.importorskip("xarray")

#: the sweep machinery's tests run with LOWTRAN7's per-task atmosphere where it is built (the set-up builds it),
#: else with the fixed tables (the atmosphere's own test below then skips, saying why)
LOWTRAN = __import__("mitsuba_ir.io.lowtran7", fromlist=["available"]).available()[0]
SPEC = {"grid": {"target_distance_m": [15000.0, 20000.0], "peak_temperature_k": [800.0]},
        "bands": ["mwir"], "integration_times_s": [1e-3], "render": {"spp": 1, "bins": 1, "oversampling": 1},
        "atmosphere": "engagement" if LOWTRAN else "fixed"}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The serial reference: every task run in this process, no Dask."""
    d = tmp_path_factory.mktemp("serial")
    spec = S.load_spec(SPEC)
    res = [S.run_task(p, spec, str(d)) for p in S.tasks(spec)]
    return spec, S.to_dataset(spec, res)


@pytest.fixture(scope="module")
def cluster():
    from dask.distributed import LocalCluster

    c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    yield c
    c.close()


def _same(a, b):
    for k in ("snr", "signal_e", "noise_total", "noise_photon", "saturated"):
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
    assert list(a["error"].values.ravel()) == list(b["error"].values.ravel())


@pytest.mark.slow
def test_distributed_equals_serial_bit_for_bit_and_opens_in_plain_xarray(serial, cluster, tmp_path):
    from dask.distributed import Client

    spec, ref = serial
    assert np.all(ref["error"].values == "") and np.all(np.isfinite(ref["snr"].values))
    out = tmp_path / "s.nc"
    with Client(cluster) as client:
        write_dataset(S.run_sweep(SPEC, out, client=client), out)
    ds = xr.open_dataset(out)  # plain xarray, default engine choice
    _same(ds, ref)
    # the same Dataset as zarr (from the cache: nothing is recomputed)
    zs = write_dataset(S.to_dataset(spec, [json.loads(f.read_text()) for f in (tmp_path / "sweep_cache").glob("*.json")]),
                         tmp_path / "s.zarr")
    _same(xr.open_zarr(zs), ref)
    assert ds["target_distance_m"].attrs["units"] == "m" and ds["integration_time"].attrs["units"] == "s"
    assert ds["snr"].attrs["long_name"].startswith("signal-to-noise")
    # physics sanity: the hot spot's SNR falls with range through the engagement's own air (the target keeps its
    # altitude, so the longer range is also a lower elevation: a more face-on wall, which with the fixed tables
    # alone raises the spot's SNR -- only the atmosphere of each engagement makes the claim)
    hs = ds["snr"].sel(pixel="hot spot", band="mwir").isel(integration_time=0, peak_temperature_k=0).values
    assert hs[1] > 0 and (hs[0] > hs[1] or not LOWTRAN)


@pytest.mark.slow
def test_external_scheduler(serial, cluster, tmp_path):
    """`--scheduler ADDRESS`: a scheduler started here (the module's LocalCluster) is used by address."""
    spec, ref = serial
    out = tmp_path / "x.nc"
    write_dataset(S.run_sweep(SPEC, out, scheduler=cluster.scheduler_address), out)
    _same(xr.open_dataset(out), ref)


@pytest.mark.slow
def test_interrupted_sweep_resumes_without_redoing_tasks(serial, tmp_path):
    spec, ref = serial
    out = tmp_path / "r.nc"
    cache = S.cache_dir(tmp_path / "r.nc")
    # "interrupted" after the first task: only its cache file exists
    first = S.tasks(spec)[0]
    S.run_task(first, spec, str(cache))
    before = (cache / f"{S.task_key(first, spec)}.json").stat().st_mtime_ns
    seen = []
    write_dataset(S.run_sweep(SPEC, out, workers=1, progress=lambda d, n, t: seen.append((d, n, t))), out)
    assert seen[0] == (1, 2, "1 cached")  # the finished task is not redone ...
    assert (cache / f"{S.task_key(first, spec)}.json").stat().st_mtime_ns == before
    _same(xr.open_dataset(out), ref)  # ... and the resumed result equals the uninterrupted one
    # a second run recomputes nothing and needs no cluster
    seen.clear()
    write_dataset(S.run_sweep(SPEC, out, progress=lambda d, n, t: seen.append((d, n, t))), out)
    assert seen == [(2, 2, "2 cached")]


def test_failing_task_is_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch):
    spec = {**SPEC, "grid": {"peak_temperature_k": [800.0, float("nan")]}}
    with pytest.raises(S.SweepError, match="finite"):
        S.load_spec(spec)
    # an impossible scenario is refused before any task runs, naming the grid point (it once failed inside every
    # task after the cluster started, and the sweep exited 0)
    with pytest.raises(S.SweepError, match=r"grid point \(hotspot_sigma_m=-1\): hotspot_sigma_m must be > 0"):
        S.load_spec({**SPEC, "grid": {"hotspot_sigma_m": [0.2, -1.0]}})
    sp = S.load_spec({**SPEC, "grid": {"hotspot_sigma_m": [0.2, 0.3]}})
    import mitsuba_ir.render.core as core

    real = core.render_scene
    calls = []

    def flaky(xml, *a, **k):  # the second task fails once (a transient fault: a full disk, a killed worker)
        calls.append(xml)
        if len(calls) == 2:
            raise RuntimeError("transient sigma fault")
        return real(xml, *a, **k)

    monkeypatch.setattr(S, "render_scene", flaky)  # (the sweep's own name of it)
    res = [S.run_task(p, sp, str(tmp_path)) for p in S.tasks(sp)]
    ds = S.to_dataset(sp, res)
    assert ds["error"].values[0] == "" and "sigma" in ds["error"].values[1]
    assert np.isfinite(ds["snr"].values[0]).all() and np.isnan(ds["snr"].values[1]).all()
    # a failure is not a result: not cached, so the next run does the task again (and here succeeds)
    assert len(list(tmp_path.glob("*.json"))) == 1
    again = [S.run_task(p, sp, str(tmp_path)) for p in S.tasks(sp)]
    assert all("error" not in r for r in again) and len(list(tmp_path.glob("*.json"))) == 2
    write_dataset(ds, tmp_path / "f.nc")
    import h5py

    with h5py.File(tmp_path / "f.nc") as f:  # on disk: the fill value, never NaN
        raw = f["snr"][...]
        assert np.all(np.isfinite(raw)) and np.all(raw[1] == -1.0)
    assert np.isnan(xr.open_dataset(tmp_path / "f.nc")["snr"].values[1]).all()


def test_a_corrupt_cache_entry_is_named_removed_and_recomputed(tmp_path):
    """A truncated task file (a killed writer, a full disk) once gave "Expecting value: line 1 column 51" naming no
    file; now a warning names it, the task runs again and its file is replaced."""
    sp = S.load_spec({**SPEC, "grid": {"target_distance_m": [15794.0]}})
    (p,) = S.tasks(sp)
    good = S.run_task(p, sp, str(tmp_path))
    f = tmp_path / f"{S.task_key(p, sp)}.json"
    f.write_text(f.read_text()[:50])
    with pytest.warns(UserWarning, match=re.escape(str(f))):
        assert S.read_cached(f) is None
    assert not f.exists()
    again = S.run_task(p, sp, str(tmp_path))
    assert again["bands"]["mwir"][0]["hot spot"]["signal_e"] == pytest.approx(good["bands"]["mwir"][0]["hot spot"]["signal_e"], rel=1e-6)
    assert json.loads(f.read_text())["key"] == good["key"]


def test_spec_errors_name_the_problem():
    for spec, msg in (({"grid": {"nosuch_m": [1.0]}}, "'nosuch_m' is not a numeric Scenario field; valid:"),
                      ({"grid": {}}, "at least one Scenario field"),
                      ({"grid": {"r0_m": [0.1]}, "bands": ["uv"]}, "bands must be"),
                      ({"grid": {"r0_m": [0.1]}, "render": {"spp": 0}},
                       "render.spp: Input should be greater than or equal to 1, got 0"),
                      ({"grid": {"r0_m": [0.1]}, "render": {"spp": 1.5}}, "render.spp: Input should be a valid integer"),
                      ({"grid": {"r0_m": [0.1]}, "render": {"foo": 1}}, "unknown key(s) ['foo'] in render"),
                      ({"grid": {"r0_m": ["a"]}}, "grid.r0_m.0: Input should be a valid number"),
                      ({"grid": {"r0_m": [float("nan")]}}, "finite numbers"),
                      ({"grid": {"r0_m": [0.1]}, "integration_times_s": [0.0]}, "finite and > 0 s"),
                      ({"grid": {"r0_m": [0.1, 0.1]}}, "repeats"),
                      ({"grid": {"r0_m": [0.1]}, "extra": 1}, "unknown key")):
        with pytest.raises(S.SweepError, match=re.escape(msg)):
            S.load_spec(spec)


@pytest.mark.slow
def test_cli_sweep(serial, tmp_path):
    import yaml

    spec, ref = serial
    f = tmp_path / "spec.yaml"
    f.write_text(yaml.safe_dump(SPEC, sort_keys=False))  # (the grid order is the dimension order)
    out = tmp_path / "new" / "folder" / "c.nc"  # the command creates its output folder
    p = subprocess.run([str(EXE), "sweep", str(f), "-o", str(out), "--workers", "1"], capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    _same(xr.open_dataset(out), ref)
    assert cf_problems(xr.open_dataset(out)) == []  # CF-1.10 as cf_xarray and UDUNITS read it
    assert xr.open_dataset(out)["peak_temperature_k"].attrs["units"] == "K"
    assert (out.parent / "c_target_distance_m.png").stat().st_size > 1000  # named after the output
    # the same tasks under another output name come from the shared cache: nothing is recomputed
    p2 = subprocess.run([str(EXE), "sweep", str(f), "-o", str(out.parent / "d.nc"), "--workers", "1"],
                        capture_output=True, text=True, timeout=600)
    assert p2.returncode == 0 and "Dask dashboard" not in p2.stderr, p2.stderr  # no cluster was needed
    _same(xr.open_dataset(out.parent / "d.nc"), ref)
    assert "Dask dashboard: http" in p.stderr  # the first run printed the dashboard's address
    bad = tmp_path / "bad.yaml"
    bad.write_text(json.dumps({"grid": {"nosuch": [1]}}))
    p = subprocess.run([str(EXE), "sweep", str(bad), "-o", str(tmp_path / "b.nc")], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "nosuch" in p.stderr


def test_saturation_is_recorded_not_warned_per_task(tmp_path, recwarn):
    from mitsuba_ir.camera.model import SaturationWarning

    spec = S.load_spec({**SPEC, "grid": {"peak_temperature_k": [800.0]}, "base": {"full_well_e": 10.0}})
    r = S.run_task(S.tasks(spec)[0], spec, str(tmp_path))
    ds = S.to_dataset(spec, [r])
    assert ds["saturated"].values.all()  # 10 e- of well: every named pixel is full
    assert not [w for w in recwarn if issubclass(w.category, SaturationWarning)]


@pytest.mark.slow
@pytest.mark.skipif(not __import__("mitsuba_ir.io.lowtran7", fromlist=["available"]).available()[0],
                    reason="LOWTRAN7 is not built here")
def test_a_range_sweep_recomputes_the_atmosphere_and_the_fixed_one_does_not(serial, tmp_path):
    """The target at 13.9 km seen from 15 and 20 km: the longer, lower line of sight runs through more air, so
    the clear-sky background pixel (path radiance to space alone) collects more than 5 % more; each task names its
    own LOWTRAN geometry. With ``atmosphere: fixed`` the background is the shipped tables' at every range, what the
    sweep used to report: equal within 1 % (measured 0.4 %: the target's light in the background pixel changes
    with the scale: the diffraction and turbulence wings of the spot)."""
    spec, ds = serial
    bg = ds["signal_e"].sel(pixel="background", band="mwir").isel(integration_time=0, peak_temperature_k=0).values
    atm = ds["atmosphere"].values[:, 0]
    assert "lowtran7" in atm[0] and atm[0] != atm[1] and "zenith" in atm[1]
    assert bg[1] > 1.05 * bg[0], bg
    fixed = S.load_spec({**SPEC, "atmosphere": "fixed"})
    res = [S.run_task(p, fixed, str(tmp_path)) for p in S.tasks(fixed)]
    dsf = S.to_dataset(fixed, res)
    bgf = dsf["signal_e"].sel(pixel="background", band="mwir").isel(integration_time=0, peak_temperature_k=0).values
    np.testing.assert_allclose(bgf[1], bgf[0], rtol=0.01)
    assert set(dsf["atmosphere"].values.ravel()) == {"shipped tables (thesis geometry)"}
    figs = atmosphere_comparison_figures(ds, dsf, tmp_path / "r.nc", "range")
    assert [f.name for f in figs][0] == "r_atmosphere_target_distance_m.png" and figs[0].stat().st_size > 10_000
    spec_file = tmp_path / "fixed.yaml"
    spec_file.write_text(json.dumps({**SPEC, "atmosphere": "fixed"}))
    p = subprocess.run([str(EXE), "sweep", str(spec_file), "-o", str(tmp_path / "x.nc"), "--compare-fixed"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "--compare-fixed" in p.stderr and not (tmp_path / "x.nc").exists()


def test_a_sweep_over_a_real_cameras_adc_bits_records_its_quantisation(tmp_path):
    """presets (a real camera per band) and a readout field in the grid: the Dataset gains the NUC-corrected code,
    the noise of the codes' conversion back to electrons and the SNR with it (a black level of 64 DN in the base).
    At 11 bits the conversion's noise at the sky is the quantisation's, LSB / sqrt(12) in electrons, and at most
    twice it: the sky's frames and the NUC's views have less than one code of noise, so each view's 16-frame average
    keeps its rounding's bias per pixel (up to 1/12 LSB^2 a view, weighted by the NUC line at the sky's signal;
    measured 1.68 x the frame's own variance); at 14 bits the LSB is 8 x smaller (still 305 e-: the preset's sky at
    1 ms loses a third of its SNR to it). Readout fields without presets, and
    presets without an ADC and a NUC, are refused."""
    import dataclasses

    from mitsuba_ir.camera.readout import Readout
    from mitsuba_ir.config.readout import preset
    from mitsuba_ir.config.scenario import DEFAULT

    spec = S.load_spec({**SPEC, "grid": {"adc_bits": [11, 14]}, "base": {"adc_offset_dn": 64.0},
                        "presets": {"mwir": "mwir_insb_14bit"}})
    res = [S.run_task(p, spec, str(tmp_path)) for p in S.tasks(spec)]
    assert all("error" not in r for r in res), res
    ds = S.to_dataset(spec, res)
    p = preset("mwir_insb_14bit")
    fw = dataclasses.replace(DEFAULT, **p.scenario).full_well_e
    sky = ds.sel(band="mwir", pixel="background").isel(integration_time=0)
    for bits in (11, 14):
        lsb_e = 1.0 / Readout(dataclasses.replace(p.readout, adc_bits=bits), fw).dn_per_e
        conv = float(sky["noise_conversion"].sel(adc_bits=bits))
        assert lsb_e / np.sqrt(12) <= conv < lsb_e / np.sqrt(12) * (2 if bits == 11 else 3), (bits, conv, lsb_e)
        assert 0 <= float(sky["dn"].sel(adc_bits=bits)) <= 2**bits - 1
    real, ideal = sky["snr_real"], sky["snr"]
    assert float(real.sel(adc_bits=11)) < 0.5 * float(ideal.sel(adc_bits=11))
    assert float(real.sel(adc_bits=11)) < float(real.sel(adc_bits=14)) < float(ideal.sel(adc_bits=14))
    assert ds["adc_bits"].attrs["units"] == "1" and ds["noise_conversion"].attrs["units"] == "count"
    with pytest.raises(S.SweepError, match="need presets"):
        S.load_spec({**SPEC, "grid": {"prnu_percent": [0.0, 2.0]}})
    with pytest.raises(S.SweepError, match="no ADC and NUC"):
        S.load_spec({**SPEC, "grid": {"prnu_percent": [0.0, 2.0]}, "presets": {"mwir": "ideal"}})
    with pytest.raises(S.SweepError, match="adc_bits"):
        S.load_spec({**SPEC, "grid": {"adc_bits": [0, 14]}, "presets": {"mwir": "mwir_insb_14bit"}})
