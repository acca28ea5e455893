"""Planted-fault checks for the crop camera's saturation, the retrieval's cases, the sweep's cache and seeds,
and output safety -- each catches one fault that once passed the whole suite (docs/mutation.md)."""
import dataclasses
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from mitsuba_ir.analysis import retrieval as RT
from mitsuba_ir.physics.radiometry import planck


def _uniform(T, eps, band, path=1e-6):
    """A rendered-looking uniform grey body, 32 x 32 render pixels, with a known path term (tests/_images.py)."""
    from _images import uniform_image

    return uniform_image(T, eps, band, n=32, path=path)


# --- faults 1 and 2: the full well ------------------------------------------------------------------------
def test_a_pixel_at_one_and_a_half_full_wells_is_flagged_and_clipped():
    """Charge between 1x and 2x the well: flagged and clipped (a flag raised at 2x the well once passed)."""
    from mitsuba_ir.camera.model import SaturationWarning
    from mitsuba_ir.camera.pipeline import run_camera
    from mitsuba_ir.config.scenario import DEFAULT

    img = _uniform(400.0, 0.8, "mwir")
    ref = run_camera(img, "insb", 1e-4)
    assert not ref.saturated.any()  # the default well (2e7 e-) holds this charge
    s = float(ref.signal_e.max())
    fw = s / 1.5  # the mean charge (signal + dark >= signal) is >= 1.5 wells everywhere
    sc = dataclasses.replace(DEFAULT, full_well_e=fw)
    with pytest.warns(SaturationWarning):
        res = run_camera(img, "insb", 1e-4, scenario=sc)
    assert res.saturated.all()
    assert float(res.frame.max()) <= fw * (1 + 1e-12)




# --- fault 3: the retrieval's cases -----------------------------------------------------------------------
def test_case_2_has_no_path_radiance_and_case_3_has_it():
    """Apparent (eps = 1) temperatures against their closed forms: case 2 models tau_atm B(T) only, case 3 adds
    the path radiance's signal tau_int sum_k c_k P_k.  A blackbody signal of 800 K without the path term is 800 K
    for case 2 (and less for case 3, which subtracts a path term that is not there); with the path term, 800 K
    for case 3.  (Case 2 once got case 3's path radiance.)"""
    img = _uniform(800.0, 1.0, "mwir", path=2e-2)
    m = RT.BandModel.from_image(img, "insb", 1e-3)
    a = np.asarray(img.attrs["mitsubaIR.tauAtm"])
    P = np.asarray(img.attrs["mitsubaIR.pathRadianceTarget_W_m-2_sr-1_nm-1"])
    emitted = 1e-3 * np.sum(m.c * a * planck(m.lam_m, 800.0) * 1e-9)  # closed form, electrons
    path = 1e-3 * np.sum(m.c * P)
    assert path > 1e-2 * emitted  # the path term is large enough to matter
    assert float(RT.apparent_temperature(emitted, m, case=2)) == pytest.approx(800.0, rel=1e-9)
    assert float(RT.apparent_temperature(emitted + path, m, case=3)) == pytest.approx(800.0, rel=1e-9)
    assert float(RT.apparent_temperature(emitted, m, case=3)) < 799.0
    assert m.offset(2) == 0.0 and m.offset(3) == pytest.approx(path, rel=1e-12)


# --- faults 4 and 5: the sweep's cache key and seeds ---------------------------------------------------------
def _spec(base, **kw):
    from mitsuba_ir.analysis.sweep import load_spec

    return load_spec({"grid": {"full_well_e": [2e7, 3e7]}, "base": base, "bands": ["mwir"],
                      "integration_times_s": [1e-4], "render": {"spp": 1, "bins": 1, "oversampling": 1}, **kw})


def test_sweep_task_key_depends_on_the_base_scenario():
    """A sweep whose base changed must not reuse the old base's cached results: the task key changes with it."""
    from mitsuba_ir.analysis.sweep import task_key, tasks

    s1, s2 = _spec({"target_distance_m": 15794.0}), _spec({"target_distance_m": 20000.0})
    p = tasks(s1)[0]
    assert task_key(p, s1) == task_key(p, _spec({"target_distance_m": 15794.0}))
    assert task_key(p, s1) != task_key(p, s2)
    assert task_key(p, s1) != task_key(tasks(s1)[1], s1)


@pytest.mark.slow
def test_sweep_tasks_draw_their_own_noise_and_reproduce_it(tmp_path):
    """Two grid points that do not change the scene (the full well) render with their own seeds: their Monte Carlo
    signals differ; the same task in a fresh cache reproduces its numbers exactly.  (Every task once rendered with
    one seed.)"""
    from mitsuba_ir.analysis.sweep import run_task, tasks

    spec = _spec({})
    t0, t1 = tasks(spec)
    a = run_task(t0, spec, str(tmp_path / "c1"))
    b = run_task(t1, spec, str(tmp_path / "c1"))
    a2 = run_task(t0, spec, str(tmp_path / "c2"))
    assert "error" not in a and "error" not in b, (a, b)
    sa = [a["bands"]["mwir"][0][k]["signal_e"] for k in sorted(a["bands"]["mwir"][0])]
    sb = [b["bands"]["mwir"][0][k]["signal_e"] for k in sorted(b["bands"]["mwir"][0])]
    sa2 = [a2["bands"]["mwir"][0][k]["signal_e"] for k in sorted(a2["bands"]["mwir"][0])]
    assert sa == sa2
    assert sa != sb


# --- faults 6 and 7: output safety --------------------------------------------------------------------------
def test_output_equal_to_input_is_refused_through_relative_paths_and_symlinks(tmp_path, monkeypatch):
    from mitsuba_ir.io.files import OutputError, refuse_overlap

    (tmp_path / "r.exr").write_bytes(b"x")
    (tmp_path / "sub").mkdir()
    (tmp_path / "link.exr").symlink_to(tmp_path / "r.exr")
    monkeypatch.chdir(tmp_path / "sub")
    for out, inp in (("../r.exr", tmp_path / "r.exr"), (tmp_path / "r.exr", "../r.exr"),
                     ("../sub/../r.exr", "../r.exr"), (tmp_path / "link.exr", tmp_path / "r.exr"),
                     ("../link.exr", "./../r.exr")):
        with pytest.raises(OutputError, match="also an input"):
            refuse_overlap([out], [inp])
    refuse_overlap(["../other.exr"], [tmp_path / "r.exr"])  # a different file is fine


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to become another user")
def test_unwritable_output_folder_is_refused_for_a_non_root_user():
    """check_writable as user 'nobody' on a root-owned 0755 folder: refused (root passes every access check, so
    the suite, run as root, never exercised it)."""
    d = Path(tempfile.mkdtemp(prefix="mir-ro-"))
    try:
        os.chmod(d, 0o755)
        code = ("import os, sys\n"
                "from mitsuba_ir.io.files import OutputError, check_writable\n"
                "os.setgid(65534); os.setuid(65534)\n"
                "try:\n"
                f"    check_writable({str(d / 'x.exr')!r})\n"
                "except OutputError as exc:\n"
                "    print('refused:', exc); sys.exit(0)\n"
                "sys.exit(3)\n")
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
        assert p.returncode == 0 and "is not writable" in p.stdout, p.stdout + p.stderr
    finally:
        os.rmdir(d)
