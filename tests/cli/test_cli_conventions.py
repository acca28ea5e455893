"""CLI conventions: shipped scenes by name, `scenes` list/copy, -D names checked first."""
import subprocess
from pathlib import Path

import pytest

from mitsuba_ir.scene.shipped import HERE as SHIPPED
from tests._cli import EXE

ROOT = Path(__file__).resolve().parents[2]



def _run(*args, **kw):
    return subprocess.run([str(EXE), *map(str, args)], capture_output=True, text=True, timeout=300, **kw)


@pytest.mark.slow
def test_scenes_lists_and_copies_without_replacing(tmp_path):
    p = _run("scenes")
    assert p.returncode == 0 and "detec_mwir" in p.stdout and "detec_lwir" in p.stdout
    dst = tmp_path / "mine"
    p = _run("scenes", "--copy-to", dst)
    assert p.returncode == 0 and (dst / "detec_mwir.xml").is_file() and (dst / "data" / "missile.ply").is_file()
    (dst / "detec_mwir.xml").write_text("edited")
    p = _run("scenes", "--copy-to", dst)
    assert p.returncode == 0 and "kept" in p.stdout and (dst / "detec_mwir.xml").read_text() == "edited"
    f = tmp_path / "file"
    f.write_text("x")
    p = _run("scenes", "--copy-to", f)
    assert p.returncode == 2 and "not a folder" in p.stderr


@pytest.mark.slow
def test_render_takes_a_shipped_name_and_checks_defines_first(tmp_path):
    out = tmp_path / "new" / "r.exr"  # render and camera create their output folders, as every command does
    p = _run("render", "detec_mwir", "-o", out, "-D", "film_size=256", "--spp", "1", "--bins", "1", "-q")
    assert p.returncode == 0 and out.is_file(), p.stderr
    assert p.stderr == ""  # -q after the command: no progress bar or status line
    cam = tmp_path / "new2" / "sub" / "c.exr"
    p = _run("camera", out, "-o", cam, "--threads", "1")
    assert p.returncode == 0 and cam.is_file() and (cam.parent / "c_pixels.csv").is_file(), p.stderr
    assert "FPA (row, col), 0-based" in p.stdout  # the pixel convention in the table header
    p = _run("render", "detec_mwir", "-o", tmp_path / "n.exr", "-D", "nosuch=3")
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and "-D nosuch: not a default of detec_mwir.xml; -D accepts:" in lines[0]
    assert "peak_temperature" in lines[0] and not (tmp_path / "n.exr").exists()
    assert "render" not in p.stdout  # refused before the progress bar starts
    # a default no object uses (the geometry the file was built for) is refused, saying how to change it, and
    # the list offers only names that work (range_m once passed the check, then Mitsuba's last line
    # "$range_m=25000" was the whole message)
    for name in ("range_m", "fpa_pixels", "elevation_deg", "focal_length_m"):
        p = _run("render", "detec_mwir", "-o", tmp_path / "n.exr", "-D", f"{name}=25000")
        lines = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(lines) == 1 and f"-D {name}: detec_mwir.xml was built for {name}=" in lines[0]
        assert "write_scene_files" in lines[0] and "sweep" in lines[0]
        accepted = lines[0].split("-D accepts: ")[1].split(", ")
        assert name not in accepted and "peak_temperature" in accepted and "range_m" not in accepted
    from mitsuba_ir.scene.info import used_defaults

    xml = (SHIPPED / "detec_mwir.xml").read_text()
    for name in used_defaults(SHIPPED / "detec_mwir.xml"):  # every accepted name is referenced
        assert f"${name}" in xml
    p = _run("render", "nosuch", "-o", tmp_path / "n.exr")
    assert p.returncode == 2 and "shipped scenes: detec_lwir, detec_mwir" in p.stderr


@pytest.mark.slow
def test_camera_writes_netcdf_with_format_nc(tmp_path):
    import xarray as xr

    src = tmp_path / "r.exr"
    p = _run("render", "detec_mwir", "-o", src, "-D", "film_size=256", "--spp", "1", "--bins", "1")
    assert p.returncode == 0, p.stderr
    out = tmp_path / "c.nc"
    p = _run("camera", src, "-o", out, "--format", "nc")
    assert p.returncode == 0, p.stderr
    ds = xr.open_dataset(out)
    assert ds["snr"].dims == ("y", "x") and ds["signal_e"].attrs["units"] == "count" and ds["snr"].shape == (256, 256)
    # CF global attributes and provenance: what made it, with which command
    assert ds.attrs["Conventions"] == "CF-1.10" and ds.attrs["source"].startswith("mitsuba-ir ")
    from tests._cf import cf_problems

    assert cf_problems(ds) == []
    assert "mitsuba-ir camera " in ds.attrs["history"] and "--format nc" in ds.attrs["history"]
    assert ds.attrs["detector"] == "insb" and ds.attrs["provenance_host_cpu"]
    p = _run("camera", src, "-o", tmp_path / "c.exr", "--format", "nc")
    assert p.returncode == 2 and "must end in .nc" in p.stderr


@pytest.mark.slow
def test_progress_goes_to_stderr_and_results_to_stdout(tmp_path):
    out = tmp_path / "r.exr"
    p = _run("render", "detec_mwir", "-o", out, "-D", "film_size=128", "--spp", "1", "--bins", "1")
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("wrote") and "━" not in p.stdout  # the result line only (wrapped at 120 columns)
    assert "━" not in p.stderr.strip()  # the (transient) bar leaves nothing behind in a captured stderr


@pytest.mark.slow
def test_quiet_verbose_threads_and_log_level(tmp_path):
    out = tmp_path / "q.exr"
    base = ["render", "detec_mwir", "-o", out, "-D", "film_size=128", "--spp", "1", "--bins", "1"]
    p = _run("-q", "--threads", "1", *base)
    assert p.returncode == 0 and p.stderr == "" and p.stdout.startswith("wrote"), p.stderr
    p = _run("-v", *base[:2], "-o", tmp_path / "v.exr", *base[4:])
    assert p.returncode == 0 and "mitsuba-ir: info: render" in p.stderr and "band mwir, 1 bins" in p.stderr, p.stderr
    for args, msg in ((["--threads", "0"], "Invalid value for '--threads': Input should be greater than or equal to 1"), (["--log-level", "loud"], "Invalid value for '--log-level': Value error, 'loud' is not one of 'debug', 'info'"),
                      (["-q", "-v"], "not both")):
        p = _run(*args, "scenes")
        assert p.returncode == 2 and msg in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    # counts are click ranges (shown in --help as x>=1), refused before any work, one line
    for cmd in (["render", "detec_mwir", "-o", tmp_path / "b.exr", "--bins", "0"], ["study", "--spp", "0"],
                ["sweep", "s.yaml", "-o", tmp_path / "s.nc", "--workers", "0"]):
        p = _run(*cmd)
        assert p.returncode == 2 and "Input should be greater than or equal to 1" in p.stderr, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1 and not (tmp_path / "b.exr").exists()


def test_choices_are_click_choices_listed_in_help_and_refused_in_one_line(tmp_path):
    """Every closed set of values is a click Choice: ``--help`` lists the values, a wrong one is a one-line usage
    error naming the option and the allowed values (exit 2) before any file is read; case does not matter."""
    src = tmp_path / "r.exr"
    src.write_bytes(b"not an exr")  # never opened: the choice is refused first
    cases = ((["camera", src, "-o", tmp_path / "c.exr", "--detector", "ccd"], "--detector", "'insb', 'hgcdte', 'mct'"),
             (["camera", src, "-o", tmp_path / "c.exr", "--alignment", "corner"], "--alignment",
              "'edge_center', 'det_center'"),
             (["camera", src, "-o", tmp_path / "c.zip", "--format", "zip"], "--format", "'exr', 'nc'"),
             (["retrieve", src, src, "--method", "guess"], "--method", "'parametric', 'inverse', 'deconvolve', 'thesis'"),
             (["bench", "-o", tmp_path / "b", "--band", "swir"], "--band", "'mwir', 'lwir'"))
    for args, opt, allowed in cases:
        p = _run(*args)
        assert p.returncode == 2 and f"Invalid value for '{opt}'" in p.stderr and allowed in p.stderr, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1 and not (tmp_path / "b").exists()
    p = _run("retrieve", src, src, "--case", "4")
    assert p.returncode == 2 and "Invalid value for '--case'" in p.stderr and "less than or equal to 3" in p.stderr
    helps = {"camera": ("<insb|hgcdte|mct>", "<edge_center|det_center>", "<exr|nc>"),
             "retrieve": ("<parametric|inverse|deconvolve|thesis>", "1<=x<=3"), "bench": ("mwir|lwir",)}
    for cmd, shown in helps.items():
        h = _run(cmd, "--help").stdout
        assert all(s in h for s in shown), (cmd, h)
    p = _run("camera", src, "-o", tmp_path / "c.exr", "--detector", "InSb")  # accepted: fails later, on the file
    assert p.returncode == 2 and "--detector" not in p.stderr, p.stderr


@pytest.mark.slow
def test_camera_writes_its_table_as_csv_and_json(tmp_path):
    import csv
    import json

    src = tmp_path / "r.exr"
    assert _run("render", "detec_mwir", "-o", src, "-D", "film_size=256", "--spp", "1", "--bins", "1").returncode == 0
    out = tmp_path / "c_0.125ms.exr"  # a dot in the stem must survive
    p = _run("camera", src, "-o", out, "--integration-time", "1.25e-4")
    assert p.returncode == 0, p.stderr
    side = json.loads((tmp_path / "c_0.125ms_pixels.json").read_text())
    rows, prov = side["rows"], side["provenance"]
    assert prov["software"].startswith("mitsuba-ir ") and prov["command"].startswith("mitsuba-ir camera ")
    assert "1.25e-4" in prov["command"] and prov["created_utc"].endswith("+00:00")
    with open(tmp_path / "c_0.125ms_pixels.csv") as f:
        crow = list(csv.DictReader(f))
    assert [r["pixel"] for r in rows] == ["hot spot", "body", "background"] == [r["pixel"] for r in crow]
    hs = rows[0]
    # the printed table shows the same numbers (4 significant digits)
    assert f"{hs['snr']:.4g}" in p.stdout and f"{hs['signal_e']:.4g}" in p.stdout
    assert abs(float(crow[0]["snr"]) - hs["snr"]) <= 1e-9 * hs["snr"]
    assert hs["noise_total_e"] ** 2 > hs["noise_photon_e"] ** 2  # the total includes the other terms
