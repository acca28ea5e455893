"""Inputs that fail loudly and runs that lose nothing: NaN/inf policy,
atomic outputs, outputs that are inputs, unwritable outputs, Ctrl-C."""
from __future__ import annotations

import hashlib
import math
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

from mitsuba_ir.physics.radiometry import band_radiance, planck
from mitsuba_ir.scene.shipped import HERE as SHIPPED
from tests._cli import EXE

SCENES = SHIPPED


# --------------------------------------------------------------------------- NaN and inf
def test_planck_and_band_radiance_propagate_nan_and_reject_infinite_temperature():
    assert math.isnan(planck(4e-6, float("nan")))
    assert math.isnan(planck(float("nan"), 300.0))
    out = band_radiance(np.array([300.0, np.nan]), 3.4e-6, 4.2e-6)
    assert math.isnan(out[1]) and out[0] == pytest.approx(0.42459272, rel=1e-8)  # published value
    assert math.isnan(band_radiance(300.0, float("nan"), 4.2e-6))
    assert planck(float("inf"), 300.0) == 0.0  # the long-wavelength limit, not 0/0
    for f in (lambda: planck(4e-6, float("inf")), lambda: band_radiance(float("inf"), 3e-6, 4e-6)):
        with pytest.raises(ValueError, match="temperature_k must be finite"):
            f()


@pytest.mark.parametrize("width_m", [1e-12, 1e-10, 1e-9, 3.9e-9, 4.1e-9, 1e-7])
def test_band_radiance_keeps_its_accuracy_in_narrow_bands(width_m):
    from scipy.integrate import quad

    lo = 4e-6
    ref = quad(lambda lam: planck(lam, 300.0), lo, lo + width_m, epsabs=0, epsrel=1e-13)[0]
    # the difference of two series values lost ~1e-16 / (width / lo) of its digits (1.8e-4 at 1e-12 m)
    assert band_radiance(300.0, lo, lo + width_m) == pytest.approx(ref, rel=1e-12)


def test_spectral_exr_writer_refuses_non_finite_values_and_leaves_nothing(tmp_path):
    from mitsuba_ir.io.files import OutputError
    from mitsuba_ir.io.spectral_exr import SpectralImage

    cube = np.ones((2, 4, 4), np.float32)
    cube[1, 2, 3] = np.nan
    with pytest.raises(OutputError, match="1 non-finite"):
        SpectralImage(np.array([4e-6, 5e-6]), {"": cube}).write(tmp_path / "a.exr")
    with pytest.raises(OutputError, match="header attribute mitsubaIR.range_m"):
        SpectralImage(np.array([4e-6, 5e-6]), {"": np.ones((2, 4, 4), np.float32)},
                      attrs={"mitsubaIR.range_m": float("nan")}).write(tmp_path / "b.exr")
    assert list(tmp_path.iterdir()) == []  # no file, no temporary


def _image(value):
    from mitsuba_ir.io.spectral_exr import SpectralImage

    return SpectralImage(np.array([4e-6, 5e-6]), {"": np.full((2, 64, 64), value, np.float32)},
                         attrs={"mitsubaIR.tag": float(value)})


def test_concurrent_writers_leave_one_complete_file(tmp_path):
    from mitsuba_ir.io.spectral_exr import read

    target = tmp_path / "same.exr"
    errors = []

    def writer(v):
        try:
            for _ in range(10):
                _image(v).write(target)
        except Exception as exc:  # pragma: no cover - the failure this test looks for
            errors.append(exc)

    ts = [threading.Thread(target=writer, args=(v,)) for v in (1.0, 2.0)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert not errors
    img = read(target)  # readable, and all of it from one writer
    v = float(img.attrs["mitsubaIR.tag"])
    assert v in (1.0, 2.0) and np.all(img.radiance == v)
    assert [p.name for p in tmp_path.iterdir()] == ["same.exr"]


def test_camera_rejects_non_finite_and_degenerate_inputs(small_mwir_render):
    import dataclasses

    from mitsuba_ir.camera.pipeline import run_camera

    img = small_mwir_render.image
    run_camera(img, "insb", 1e-3)  # the clean image works
    bad = img.radiance.copy()
    bad[0, 5, 5] = np.nan  # one NaN used to zero every pixel's signal and SNR
    with pytest.raises(ValueError, match="1 non-finite"):
        run_camera(dataclasses.replace(img, layers={**img.layers, "": bad}), "insb", 1e-3)
    for key, val in (("mitsubaIR.range_m", float("nan")), ("mitsubaIR.imagePlanePixel_m", 0.0)):
        with pytest.raises(ValueError, match=key):
            run_camera(dataclasses.replace(img, attrs={**img.attrs, key: val}), "insb", 1e-3)
    with pytest.raises(ValueError, match="finite"):
        run_camera(img, "insb", float("inf"))


def test_plugins_reject_non_finite_temperatures(mi_spectral):
    mi = mi_spectral
    for d in ({"type": "thermal", "temperature": float("nan")},
              {"type": "gaussian_hotspot", "peak_temperature": float("inf")},
              {"type": "gaussian_hotspot", "sigma": float("nan")}):
        with pytest.raises(Exception, match="finite"):
            mi.load_dict(d)


def test_sky_bands_lobe_width_and_temperature_maps_are_validated(mi_spectral):
    mi = mi_spectral
    ok = {"type": "banded_sky", "edges": "90", "band_0": {"type": "uniform", "value": 1.0},
          "band_1": {"type": "uniform", "value": 2.0}}
    mi.load_dict(ok)
    for bad in ({"type": "uniform", "value": float("nan")},
                {"type": "irregular", "wavelengths": "3000, 5000", "values": "1, inf"}):
        with pytest.raises(Exception, match="band_1 must be finite and >= 0"):
            mi.load_dict({**ok, "band_1": bad})
    with pytest.raises(Exception, match="edges must list at least one zenith angle"):
        mi.load_dict({"type": "banded_sky", "edges": "", "band_0": {"type": "uniform", "value": 1.0}})
    for data in (np.zeros((0, 0), np.float32), np.full(5, 300.0, np.float32)):
        with pytest.raises(Exception, match="non-empty 2D array"):
            mi.load_dict({"type": "temperature_map", "data": mi.TensorXf(data)})
    with pytest.raises(Exception, match=r"e \(specular lobe width\) must be <= 100"):
        mi.load_dict({"type": "sandford_robertson", "e": 1e30})


# --------------------------------------------------------------------------- the CLI loses nothing
def _run(*args, **kw):
    return subprocess.run([str(EXE), *map(str, args)], capture_output=True, text=True, timeout=300, **kw)


@pytest.mark.slow
def test_cli_refuses_outputs_that_are_inputs_and_unwritable_outputs(tmp_path):
    src = tmp_path / "r.exr"
    p = _run("render", SCENES / "detec_mwir.xml", "-o", src, "-D", "film_size=128", "--spp", "1", "--bins", "1")
    assert p.returncode == 0, p.stderr
    digest = hashlib.sha256(src.read_bytes()).hexdigest()
    for out in (src, tmp_path / "r_irradiance.exr"):  # the render, and an output whose side output is the input
        victim = tmp_path / "r_irradiance.exr"
        if out.name == "r_irradiance.exr":
            victim.write_bytes(src.read_bytes())
            p = _run("camera", victim, "-o", tmp_path / "r.exr")
        else:
            p = _run("camera", src, "-o", out)
        assert p.returncode == 2 and "also an input" in p.stderr, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1
    assert hashlib.sha256(src.read_bytes()).hexdigest() == digest
    # saturation: one warning line on stderr, exit 0, the flag in the output; a bad --full-well is refused
    src2 = tmp_path / "r2.exr"
    p = _run("render", SCENES / "detec_mwir.xml", "-o", src2, "-D", "film_size=256", "--spp", "1", "--bins", "1")
    p = _run("camera", src2, "-o", tmp_path / "sat.exr", "--integration-time", "1e3")
    assert p.returncode == 0, p.stderr
    warn = [ln for ln in p.stderr.splitlines() if "saturate" in ln]
    assert len(warn) == 1 and warn[0].startswith("mitsuba-ir: warning: ") and "full well 2e+07 e-" in warn[0]
    p = _run("camera", src2, "-o", tmp_path / "fw.exr", "--full-well", "-1")
    assert p.returncode == 2 and "--full-well must be finite and > 0" in p.stderr
    (tmp_path / "dir.exr").mkdir()
    t0 = time.perf_counter()
    (tmp_path / "afile").write_text("")
    for out, msg in ((tmp_path / "afile" / "x.exr", "afile is a file, not a folder"), (tmp_path / "dir.exr", "is a folder")):
        p = _run("render", SCENES / "detec_mwir.xml", "-o", out, "--spp", "64")
        assert p.returncode == 2 and msg in p.stderr, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1
    assert time.perf_counter() - t0 < 30  # refused before rendering (a render at 64 spp takes ~15 s)
    p = _run("render", SCENES / "detec_mwir.xml", "-o", tmp_path / "n.exr", "-D", "peak_temperature=nan")
    assert p.returncode == 2 and "finite" in p.stderr and not (tmp_path / "n.exr").exists()
    p = _run("render", SCENES / "detec_mwir.xml", "-o", tmp_path / "e.exr", "-D", "e=1e30")
    assert p.returncode == 2 and "must be <= 100" in p.stderr and not (tmp_path / "e.exr").exists()
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr


@pytest.mark.slow
def test_ctrl_c_during_a_render_exits_130_and_writes_nothing(tmp_path):
    out = tmp_path / "big.exr"
    proc = subprocess.Popen([str(EXE), "render", str(SCENES / "detec_mwir.xml"), "-o", str(out), "--spp", "256"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(6)  # imports and the first passes (the full render takes > 40 s)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    assert list(tmp_path.iterdir()) == []  # no output, no temporary


def test_obj_with_latin1_bytes_loads(tmp_path):
    from mitsuba_ir.scene.geometry import load_mesh

    obj = tmp_path / "caf\u00e9.obj"
    obj.write_bytes("# mod\u00e8le cr\u00e9\u00e9 \u00e0 Orl\u00e9ans\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n".encode("latin-1"))
    m = load_mesh(obj)
    assert len(m.faces) == 4
    assert m.area == pytest.approx(1.5 + math.sqrt(3) / 2, rel=1e-9)  # three right triangles + the slanted face


@pytest.mark.slow
def test_bad_variant_and_huge_film_are_one_line_errors(tmp_path):
    p = _run("render", SCENES / "detec_mwir.xml", "-o", tmp_path / "v.exr", "--variant", "nosuch")
    assert p.returncode == 2 and "unknown Mitsuba variant" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    p = _run("render", SCENES / "detec_mwir.xml", "-o", tmp_path / "v.exr", "-D", "film_size=65536")
    assert p.returncode == 2 and "film_size 65536 exceeds" in p.stderr and len(p.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_demo_never_replaces_an_earlier_run(tmp_path):
    (tmp_path / "detec_mwir.exr").write_bytes(b"user's file")
    p = subprocess.run([str(EXE), "demo", "--quick", "--out-dir", str(tmp_path)], capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "detec_mwir.exr").read_bytes() == b"user's file"
    runs = [d for d in tmp_path.iterdir() if d.is_dir() and d.name.startswith("run-")]
    assert len(runs) == 1 and (runs[0] / "snr_maps.png").is_file()


@pytest.mark.slow
def test_version_and_bare_command():
    from importlib.metadata import version

    p = _run("--version")
    assert p.returncode == 0 and p.stdout.strip() == f"mitsuba-ir {version('mitsuba-ir')}"
    p = _run()
    assert p.returncode == 0 and "study" in p.stdout and "error" not in p.stderr
