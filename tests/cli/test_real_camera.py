"""The real camera from the command line: integer codes at the dn level with the readout in the header, the NUC
flattening a uniform scene, the 8-bit display, the apparent radiance of a uniform scene (closed form), and
``characterize`` writing the EMVA 1288 given/measured pair."""
from __future__ import annotations

import json

import numpy as np
import pytest

from tests._cli import run_cli


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    """A small render of the default MWIR scene (oversampling 2, 2 bins)."""
    d = tmp_path_factory.mktemp("real")
    p = d / "m.exr"
    r = run_cli("-q", "render", "detec_mwir", "-o", p, "-D", "film_size=512", "--spp", "4", "--bins", "2")
    assert r.returncode == 0, r.stderr[-2000:]
    return d, p


def _camera(d, p, name, *opts):
    from mitsuba_ir.io.camera_exr import read_camera_exr

    out = d / f"{name}.exr"
    r = run_cli("-q", "camera", p, "-o", out, *opts)
    assert r.returncode == 0, r.stderr[-2000:]
    return read_camera_exr(out), out, r


def test_dn_level_writes_integer_codes_the_readout_and_its_maps(scene):
    d, p = scene
    (ch, h), out, r = _camera(d, p, "dn", "--preset", "mwir_insb_14bit", "--output-level", "dn")
    f = ch["frame"]
    assert np.all(f == np.round(f)) and f.min() >= 0 and f.max() <= 2 ** 14 - 1
    assert h.output_level == "dn" and h.adc_bits == 14 and h.nuc_temperatures_k == "290,500"
    assert "prnu_percent=1.5" in h.readout and "dsnu_e=25000" in h.readout
    assert (out.with_name("dn_fpn.exr")).is_file() and "dn_fpn.exr" in r.stdout
    # the sky round the target is uniform: the NUC removes the fixed pattern there (a raw spread of ~90 DN, offsets
    # and columns) down to the temporal noise (~0.3 DN at 5e3 e- and 305 e-/DN)
    sky = (slice(0, 40), slice(0, 40))
    raw, nuc = ch["dn_raw"][sky], f[sky]
    assert np.std(raw) > 30 * np.std(nuc) and np.std(nuc) < 1.5


def test_display_level_is_eight_bit_and_radiance_level_is_the_scenes_band_radiance(scene):
    d, p = scene
    (ch, h), _, _ = _camera(d, p, "disp", "--preset", "lwir_mct_14bit", "--output-level", "display", "--agc",
                            "linear")
    assert h.output_level == "display" and ch["frame"].max() <= 255 and ch["frame"].min() >= 0
    from mitsuba_ir.io.spectral_exr import read

    img = read(p)
    (ch, h), _, _ = _camera(d, p, "rad", "--output-level", "radiance")
    # far from the target the sky: the band's path radiance to space, plus the diffraction wings of the hot spot
    # (0.09 % at the corner; the closed form on a uniform scene: tests/unit/camera/test_real_array.py)
    band = float(np.sum(np.asarray(img.header.path_radiance_space) * np.asarray(img.header.bin_widths_nm)))
    corner = ch["frame"][:20, :20]
    assert np.all(corner >= band * (1 - 1e-6)) and np.all(corner < band * 1.002)
    assert h.output_level == "radiance" and h.adc_bits is None  # the ideal array's tap point


def test_characterize_writes_given_and_measured(tmp_path):
    out = tmp_path / "ch"
    r = run_cli("-q", "characterize", "--preset", "mwir_insb_14bit", "--prnu-percent", "2", "-o", out,
                timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads((out / "emva1288.json").read_text())
    for k in ("conversion_gain_e_per_dn", "read_noise_e", "dsnu_e", "prnu_percent", "netd_k"):
        assert np.isfinite(doc["given"][k]) and np.isfinite(doc["measured"][k]), k
    assert doc["given"]["nominal_prnu_percent"] == 2.0
    assert abs(doc["measured"]["prnu_percent"] / doc["given"]["prnu_percent"] - 1) < 0.05
    assert (out / "ptc.png").stat().st_size > 5000 and (out / "residual_nonuniformity.png").stat().st_size > 5000


def test_a_moving_line_of_sight_from_the_command_line_smears_and_says_so(scene, tmp_path):
    from mitsuba_ir.camera import temporal

    d, p = scene
    psd = tmp_path / "psd.csv"
    psd.write_text("# flat to 500 Hz, then to zero at 2 kHz\nfrequency_hz,psd_rad2_per_hz\n0,1e-14\n500,1e-14\n"
                   "2000,0\n")
    (ch0, h0), _, _ = _camera(d, p, "still")
    (ch, h), _, r = _camera(d, p, "moving", "--los-rate-urad-s", "4000,0", "--jitter-psd", psd, "--row-time-us", "20")
    f, tau = 6.0, h.integration_time_s
    assert h.smear_m == pytest.approx(4e-3 * f * tau, rel=1e-9)
    w, _ = temporal.jitter_split([0, 500, 2000], [1e-14, 1e-14, 0], tau)
    assert h.jitter_within_rad == pytest.approx(np.sqrt(w), rel=1e-9)
    assert "row_time_s=2e-05" in h.motion and "jitter_psd=psd.csv" in h.motion
    # the motion moves signal about and keeps it: the hot spot's peak drops, the frame's total stays
    s0, s1 = ch0["signal_e"], ch["signal_e"]
    assert s1.max() < s0.max() and s1.sum() == pytest.approx(s0.sum(), rel=1e-4)


def test_a_defect_map_from_the_command_line_lands_in_the_maps_and_the_header(scene, tmp_path):
    from mitsuba_ir.io.camera_exr import fixed_pattern_path, read_camera_exr

    d, p = scene
    m = tmp_path / "defects.csv"
    m.write_text("row,col,kind\n7,9,dead\n100,3,hot\n")
    (ch, h), out, _ = _camera(d, p, "defects", "--preset", "mwir_insb_14bit", "--defect-map", m, "--output-level", "dn")
    fpn, _ = read_camera_exr(fixed_pattern_path(out))
    assert fpn["dead"][7, 9] == 1 and fpn["hot"][100, 3] == 1 and fpn["nuc.bad"][7, 9] == 1
    assert "defects_listed=2" in h.readout and ch["dn_raw"][100, 3] == 2**14 - 1


def test_more_readout_fields_from_the_command_line_and_their_refusals(scene, tmp_path):
    """--readout FIELD=VALUE,...: stuck and hot pixels and a column offset on top of the preset -- in the maps at
    their rates (each stuck pixel at its own code in the raw frame), in the header; a malformed item, an unknown
    field, a bad value or a field given twice is one line, exit 2, nothing written."""
    from mitsuba_ir.io.camera_exr import fixed_pattern_path, read_camera_exr

    d, p = scene
    (ch, h), out, _ = _camera(d, p, "more", "--preset", "mwir_insb_14bit", "--output-level", "dn", "--readout",
                              "stuck_pixel_rate=0.01,hot_pixel_rate=0.002,column_offset_e=5e4")
    fpn, _ = read_camera_exr(fixed_pattern_path(out))
    stuck = fpn["stuck"] == 1
    assert 0.006 < stuck.mean() < 0.014 and 0.001 < (fpn["hot"] == 1).mean() < 0.004
    np.testing.assert_array_equal(ch["dn_raw"][stuck], fpn["stuck_dn"][stuck])
    assert np.all(fpn["nuc.bad"][stuck] == 1)
    col = fpn["offset_e"] - np.median(fpn["offset_e"], axis=0)  # the column offsets: one per column, ~5e4 e-
    assert np.std(np.median(fpn["offset_e"], axis=0)) > 2e4 and np.std(col) < 0.5 * 5e4
    assert "stuck_pixel_rate=0.01" in h.readout and "column_offset_e=50000" in h.readout
    for bad, msg in (("prnu_percent", "FIELD=VALUE"), ("nosuch=1", "is not a readout field"),
                     ("adc_bits=12.5", "must be an integer"), ("stuck_pixel_rate=2", "stuck_pixel_rate must be in"),
                     ("prnu_percent=nan", "prnu_percent must be a finite")):
        o = tmp_path / "bad.exr"
        r = run_cli("-q", "camera", p, "-o", o, "--preset", "mwir_insb_14bit", "--readout", bad)
        assert r.returncode == 2 and msg in r.stderr and len(r.stderr.strip().splitlines()) == 1, (bad, r.stderr)
        assert not o.exists()
    r = run_cli("-q", "camera", p, "-o", tmp_path / "b.exr", "--adc-bits", "12", "--readout", "adc_bits=10")
    assert r.returncode == 2 and "give it once" in r.stderr
