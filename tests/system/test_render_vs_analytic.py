"""Geometry, atmosphere, spectral EXR, analytic forms, and render regressions against them."""
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from mitsuba_ir.io.spectral_exr import SpectralImage, channel_name, parse_channel, read
from mitsuba_ir.physics import analytic as an
from mitsuba_ir.physics import atmosphere as am
from mitsuba_ir.physics.bins import Bins
from mitsuba_ir.render.core import render_scene
from mitsuba_ir.scene import geometry as geo
from mitsuba_ir.scene.builder import DetecConfig, build_xml
from mitsuba_ir.scene.info import scene_info
from mitsuba_ir.scene.shipped import HERE as SHIPPED

ROOT = Path(__file__).resolve().parents[2]
SCENES = SHIPPED
EL = 61.6501055


# --------------------------------------------------------------------------- geometry
def test_faceting_tolerance_and_mesh_area():
    n = geo.segments_for_tolerance(1e-4)
    assert geo.faceting_error(n) <= 1e-4 < geo.faceting_error(n - 1)
    m = geo.cylinder(0.5, 3.0, 256)
    # N-gon prism: side area N * chord * L, caps N/2 r^2 sin(2 pi/N)
    chord = 2 * 0.5 * math.sin(math.pi / 256)
    exact = 256 * chord * 3.0 + 2 * 0.5 * 256 * 0.25 * math.sin(2 * math.pi / 256)
    assert m.area == pytest.approx(exact, rel=1e-9)
    assert abs(m.area / (2 * math.pi * 0.5 * 3 + 2 * math.pi * 0.25) - 1) < 1e-4
    assert m.visual.uv.min() >= 0 and m.visual.uv.max() <= 1


def test_shipped_mesh_is_the_generated_one(tmp_path):
    import trimesh

    from mitsuba_ir.scene.builder import DetecConfig

    n = DetecConfig().segments
    m = trimesh.load(SCENES / "data" / "missile.ply", process=False)
    assert len(m.faces) == 4 * n
    r = np.hypot(m.vertices[:, 0], m.vertices[:, 1])
    from mitsuba_ir.config.scenario import DEFAULT as sc

    z0, z1 = -sc.hotspot_height_m, sc.target_length_m - sc.hotspot_height_m  # spot centre at z = 0
    assert m.vertices[:, 2].min() == pytest.approx(z0, abs=1e-6) and m.vertices[:, 2].max() == pytest.approx(z1, abs=1e-6)
    side = (np.abs(m.vertices[:, 2] - z0) < 1e-6) | (np.abs(m.vertices[:, 2] - z1) < 1e-6)
    assert np.allclose(r[side & (r > 0.1)], 0.5, atol=1e-6)
    # one flat face looks straight at the observer (-Y): its centre is at azimuth -90 deg
    az = np.degrees(np.arctan2(m.vertices[side & (r > 0.1), 1], m.vertices[side & (r > 0.1), 0]))
    assert np.min(np.abs(((az + 90 + 180) % 360) - 180)) == pytest.approx(180 / n, abs=1e-4)


def test_shipped_scenes_match_the_generator():
    for band in ("mwir", "lwir"):
        assert (SCENES / f"detec_{band}.xml").read_text() == build_xml(DetecConfig(band=band)), \
            f"mitsuba_ir/scene/shipped/detec_{band}.xml is stale: run mitsuba_ir.scene.builder.write_scene_files()"


def test_projected_area_formula_vs_the_mesh():
    """The closed form against a different algorithm: half the sum over the faces of a fine
    cylinder mesh of |n . d| x area (a convex body's projected area), at several elevations."""
    m = geo.cylinder(0.5, 3.0, 2048, caps=True)
    for el in (0.0, 0.3, math.radians(61.65), math.pi / 2):
        d = np.array([0.0, -math.cos(el), -math.sin(el)])
        proj = 0.5 * np.sum(np.abs(m.face_normals @ d) * m.area_faces)
        assert geo.projected_area_cylinder(0.5, 3.0, el) == pytest.approx(proj, rel=2e-6)


# --------------------------------------------------------------------------- atmosphere
def test_default_atmosphere_band_means_and_units():
    a = am.default()
    assert a.band_mean("tau", 3.4e-6, 4.2e-6) == pytest.approx(0.618, abs=5e-4)
    assert a.band_mean("tau", 8.5e-6, 12e-6) == pytest.approx(0.617, abs=5e-4)
    # README: earthshine peak 8.6e-4 W/(cm^2 sr um) near 10.2 um -> SI x 1e10
    k = a.incident_zenith_deg.index(180.0)
    assert a.incident[k].max() == pytest.approx(8.6e-4 * 1e10, rel=0.01)
    assert a.wavelength_m[0] == pytest.approx(2.994e-6, rel=1e-3)


def test_per_wavenumber_column_agrees_with_per_um_column():
    """The shipped file carries the path radiance per um and per cm^-1: L_nu = L_lambda lambda^2 / 1e4
    (lambda in um), read straight from the CSV, and read_table's SI value equals the per-um column x 1e10."""
    import csv

    rows = list(csv.DictReader(open(am.data_dir() / "obs_to_target_ihaze4_vis23.csv")))
    lam_um = np.array([float(r["wavelength_um"]) for r in rows])
    per_um = np.array([float(r["path_radiance_W_cm-2_sr-1_um-1"]) for r in rows])
    per_cm = np.array([float(r["path_radiance_W_cm-2_sr-1_(cm-1)-1"]) for r in rows])
    assert np.allclose(per_cm, per_um * lam_um**2 / 1e4, rtol=2e-3)
    lam, t = am.read_table(am.data_dir() / "obs_to_target_ihaze4_vis23.csv")
    order = np.argsort(lam_um)
    assert np.allclose(t["path_radiance"], per_um[order] * 1e10, rtol=1e-6)


def test_csv_with_wavelength_axis_and_si_units(tmp_path):
    a = am.default()
    lam_um = a.wavelength_m * 1e6
    p = tmp_path / "t.csv"
    rows = ["wavelength_um,transmittance,path_radiance_W_m-2_sr-1_um-1"]
    rows += [f"{l:.9g},{t:.9g},{r * 1e-6:.9g}" for l, t, r in zip(lam_um[::-1], a.tau[::-1], a.path_target[::-1])]
    p.write_text("\n".join(rows))
    lam, d = am.read_table(p)
    assert np.allclose(lam, a.wavelength_m, rtol=1e-8)
    assert np.allclose(d["path_radiance"], a.path_target, rtol=1e-6)


def test_bad_csv_names_the_problem(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("freq,transmittance\n1,2\n3,4\n")
    with pytest.raises(am.AtmosphereError, match="spectral axis"):
        am.read_table(p)
    p.write_text("wavelength_um,transmittance\n1,0.5\n2,x\n")
    with pytest.raises(am.AtmosphereError, match="non-numeric"):
        am.read_table(p)


def test_tape7_reader_round_trip(tmp_path):
    a = am.default()
    nu = 1e-2 / a.wavelength_m  # cm^-1
    rad_cm = a.path_target / 1e4 * 100 / nu**2 / 1e4  # W/(m^2 sr m) -> W/(cm^2 sr cm^-1)
    # check the inverse by the thesis eq. 3.18: L_lambda[W/(cm2 sr um)] = 1e-4 nu^2 L_nu
    assert np.allclose(1e-4 * nu**2 * rad_cm, a.path_target * 1e-10, rtol=1e-12)
    lines = ["tape7 synthetic (MODTRAN layout)", " FREQ TOT_TRANS PTH_THRML THRML_SCT TOTAL_RAD",
             " CM-1 TRANS W/CM2-SR-CM-1 W/CM2-SR-CM-1 W/CM2-SR-CM-1"]
    lines += [f" {n:9.2f} {t:.6e} {r:.6e} 0.0 {r:.6e}" for n, t, r in zip(nu, a.tau, rad_cm)]
    lines.append(" -9999.")
    p = tmp_path / "tape7"
    p.write_text("\n".join(lines))
    lam, d = am.read_tape7(p)
    assert np.allclose(lam, a.wavelength_m, rtol=1e-6)
    assert np.allclose(d["path_radiance"], a.path_target, rtol=1e-5)
    assert np.allclose(d["transmittance"], a.tau, rtol=1e-6)


# --------------------------------------------------------------------------- analytic
def test_band_weights_thesis_exact_and_erratum():
    t = an.thesis_band_weights()
    assert np.allclose(t, an.THESIS_WEIGHTS_PRINTED_SR, atol=0.005)  # eq. 3.24's printed values
    assert t.sum() == pytest.approx(math.pi)
    # printed eq. 3.23 RHS pi(sin^2 t2 - sin^2 t1) is twice its integral: band 1 would be 0.46
    assert math.pi * math.sin(math.radians(22.5)) ** 2 == pytest.approx(2 * t[0])
    v = an.vertical_band_weights()
    assert np.allclose(v, [0.0391, 0.7854, 1.4925, 0.7854, 0.0391], atol=1e-4)
    assert v.sum() == pytest.approx(math.pi)
    # independent quadrature of max(0, n.w) over each zenith band for a horizontal normal
    z = np.linspace(0, math.pi, 200001)
    k = 2 * np.sin(z) ** 2  # int max(0, sin z cos phi) dphi * sin z
    edges = np.radians([0, 22.5, 67.5, 112.5, 157.5, 180])
    q = [np.trapezoid(np.where((z >= a) & (z <= b), k, 0), z) for a, b in zip(edges, edges[1:])]
    assert np.allclose(q, v, atol=1e-4)


def test_irradiance_general_tilt_matches_closed_forms():
    one = np.ones((6, 1))
    pz = (0, 28.4, 45, 90, 135, 180)
    for tilt in (0.0, 37.0, 90.0, 151.0, 180.0):
        assert an.irradiance(pz, one, tilt)[0] == pytest.approx(math.pi, rel=1e-6)  # uniform sky: pi L
    # a sky bright only above the horizon: up-facing sees pi, down-facing 0, vertical pi/2
    L = np.array([[1.0], [1.0], [1.0], [1.0], [0.0], [0.0]])
    flat = an.irradiance(pz, L, 90.0, interpolate=False, edges_deg=(10, 30, 60, 90, 150))
    assert flat[0] == pytest.approx(math.pi / 2, rel=1e-6)
    assert an.irradiance(pz, L, 0.0, interpolate=False, edges_deg=(10, 30, 60, 90, 150))[0] == pytest.approx(math.pi, rel=1e-9)
    assert an.irradiance(pz, L, 180.0, interpolate=False, edges_deg=(10, 30, 60, 90, 150))[0] == pytest.approx(0, abs=1e-12)
    # tilted 60 deg from zenith under the upper-hemisphere sky: (pi/2)(1 + cos 60)
    assert an.irradiance(pz, L, 60.0, interpolate=False, edges_deg=(10, 30, 60, 90, 150))[0] == \
        pytest.approx(math.pi / 2 * 1.5, rel=1e-7)


def test_specular_direction_and_lens():
    assert an.specular_zenith_deg(EL, 90.0) == pytest.approx(90 - EL)
    assert an.specular_zenith_deg(EL, 180.0) == pytest.approx(90 + EL)
    s_img = an.image_distance(6.0, 15794.0)
    assert 1 / 6.0 == pytest.approx(1 / 15794.0 + 1 / s_img)
    assert an.effective_aperture(0.6, 0.2) == pytest.approx(math.pi / 4 * 0.32)


# --------------------------------------------------------------------------- spectral EXR
def test_channel_names_follow_fichet():
    assert channel_name(3.4e-6) == "S0.3400,000000nm"
    assert channel_name(3.425e-6, "emission") == "emission.S0.3425,000000nm"
    assert parse_channel("emission.S0.3425,000000nm") == ("emission", pytest.approx(3.425e-6))
    assert parse_channel("A") is None


def test_exr_round_trip_and_no_partial_file(tmp_path):
    lam = np.array([3.5e-6, 3.7e-6])
    cube = np.random.default_rng(0).random((2, 8, 9)).astype(np.float32)
    img = SpectralImage(lam, {"": cube, "emission": cube * 2}, {"A": cube[0]}, {"mitsubaIR.range_m": 15794.0})
    p = img.write(tmp_path / "x.exr")
    back = read(p)
    assert np.array_equal(back.radiance, cube) and np.array_equal(back.layers["emission"], cube * 2)
    assert back.attrs["spectralLayoutVersion"] == "1.0" and back.attrs["emissiveUnits"] == "W.m^-2.sr^-1"
    assert "nm^-1" in back.attrs["mitsubaIR.radianceUnits"]
    assert back.attrs["mitsubaIR.range_m"] == pytest.approx(15794.0)
    bad = SpectralImage(lam, {"": cube[:1]})
    with pytest.raises(ValueError):
        bad.write(tmp_path / "y.exr")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["x.exr"]


# --------------------------------------------------------------------------- bins
def test_bins_partition_of_unity_and_means():
    B = Bins(3.4e-6, 4.2e-6, 8)
    w = B.weights
    assert np.allclose(w.sum(0), 1.0)
    integ = [np.trapezoid(wk, B.grid_m) for wk in w]
    assert np.allclose(integ, B.width_m, rtol=1e-12)
    # the mean of a linear function over a symmetric response is its value at the centre
    m = B.mean(lambda l: 2 * l + 1)
    assert np.allclose(m[1:-1], 2 * B.centers_m[1:-1] + 1, rtol=1e-12)
    assert np.sum(B.mean(lambda l: l**3) * B.width_m) == pytest.approx((4.2e-6**4 - 3.4e-6**4) / 4, rel=1e-9)


# --------------------------------------------------------------------------- render regressions
def _uniform_render(band, T, rho_s, rho_d, film=128, spp=512, bins=4, **kw):
    ov = {"film_size": film, "peak_temperature": T, "body_temperature": T, "rho_spec": rho_s, "rho_diff": rho_d}
    return render_scene(SCENES / f"detec_{band}.xml", None, ov, spp=spp, bins=bins, **kw)


def _surface_reference(atm, B, T, rho_s, rho_d, normal_zenith):
    zen = atm.incident_zenith_deg

    def f(l):
        prof = np.array([atm.incident_radiance(l, k) for k in range(len(zen))])
        E = an.irradiance(zen, prof, normal_zenith)
        Ls = an.profile_at(an.specular_zenith_deg(EL, normal_zenith), zen, prof)[0]
        Ls_ = an.lambertian_surface_radiance(l, T, rho_s, rho_d, E, Ls)
        return an.at_aperture_radiance(l, atm.transmittance(l), Ls_, atm.path_radiance(l, "target")) * 1e-9
    return B.mean(f)


@pytest.fixture(scope="module")
def mwir_uniform(mi_spectral):
    return _uniform_render("mwir", 300.0, 0.2, 0.3)


@pytest.fixture(scope="module")
def lwir_uniform(mi_spectral):
    return _uniform_render("lwir", 300.0, 0.2, 0.3)


def _side_and_cap(img):
    A = img.extra["A"]
    ys, xs = np.nonzero(A > 0.99999)
    span = ys.max() - ys.min()
    side = ys <= ys.min() + int(0.55 * span)
    px_m = 2 * 8.42346667 / A.shape[0]
    cap = ys >= ys.max() - int(0.35 / px_m)  # the lowest 0.35 m of the 0.88 m tall projected bottom cap
    return (ys[side], xs[side]), (ys[cap], xs[cap])


@pytest.mark.slow
@pytest.mark.parametrize("which", ["mwir", "lwir"])
def test_lambertian_limit_pixels_match_analytic(which, mwir_uniform, lwir_uniform):
    r = mwir_uniform if which == "mwir" else lwir_uniform
    T = 300.0
    img = r.image
    B = Bins(r.info.lo_m, r.info.hi_m, 4)
    atm = am.default()
    (sy, sx), (cy, cx) = _side_and_cap(img)
    assert len(sy) >= 40
    side_ref = _surface_reference(atm, B, T, 0.2, 0.3, 90.0)
    cap_ref = _surface_reference(atm, B, T, 0.2, 0.3, 180.0)
    side = img.radiance[:, sy, sx].mean(1)
    assert np.max(np.abs(side / side_ref - 1)) < 1e-3
    cap = img.radiance[:, cy, cx].mean(1)
    assert np.max(np.abs(cap / cap_ref - 1)) < 3e-3
    # the side and the cap differ by much more than the tolerance (the test has teeth)
    assert np.max(np.abs(side_ref / cap_ref - 1)) > 0.02


@pytest.mark.slow
def test_background_pixels_are_the_space_path_radiance_exactly(mwir_uniform):
    img = mwir_uniform.image
    B = Bins(mwir_uniform.info.lo_m, mwir_uniform.info.hi_m, 4)
    lp = B.mean(lambda l: am.per_nm(am.default().path_radiance(l, "space")))
    bg = img.extra["A"] == 0
    assert bg.sum() > 0.9 * bg.size
    assert np.allclose(img.radiance[:, bg], lp[:, None].astype(np.float32), rtol=1e-6, atol=0)


@pytest.mark.slow
def test_layers_sum_and_image_energy_equals_silhouette_flux(mwir_uniform):
    r = mwir_uniform
    img = r.image
    A = img.extra["A"]
    atm = am.default()
    B = Bins(r.info.lo_m, r.info.hi_m, 4)
    lp_t = B.mean(lambda l: am.per_nm(atm.path_radiance(l, "target")))
    lp_s = B.mean(lambda l: am.per_nm(atm.path_radiance(l, "space")))
    parts = img.layers["emission"] + img.layers["diffuse"] + img.layers["specular"]
    path = A[None] * lp_t[:, None, None] + (1 - A[None]) * lp_s[:, None, None]
    assert np.allclose(parts + path, img.radiance, rtol=2e-6, atol=1e-12)
    # energy: sum over pixels of (target radiance) x pixel area = sum over faces of L x projected area
    px_m = 2 * 8.42346667 / r.info.film_size
    el = math.radians(EL)
    from mitsuba_ir.config.scenario import DEFAULT as sc

    a_side = 2 * 0.5 * sc.target_length_m * math.cos(el) * (1 - geo.faceting_error(256) / 2)
    a_cap = 256 / 2 * 0.25 * math.sin(2 * math.pi / 256) * math.sin(el)
    assert A.sum() * px_m**2 == pytest.approx(a_side + a_cap, rel=2e-3)
    tgt_rad = lambda nz: _surface_reference(atm, B, 300.0, 0.2, 0.3, nz) - lp_t  # noqa: E731  (tau L_surface)
    expected = tgt_rad(90.0) * a_side + tgt_rad(180.0) * a_cap  # W/(sr nm)
    got = parts.sum(axis=(1, 2)) * px_m**2
    assert np.allclose(got, expected, rtol=3e-3)


@pytest.mark.slow
def test_skips_work_the_scene_does_not_need(mi_spectral):
    r = render_scene(SCENES / "detec_mwir.xml", None, {"film_size": 64, "rho_spec": 0.0}, spp=4, bins=2)
    assert "specular" in r.skipped and "specular" not in r.passes
    assert r.crop is not None and r.crop[2] * r.crop[3] < 0.25 * 64 * 64
    assert np.all(r.image.layers["specular"] == 0)


def test_b_positive_blackbody_corner_error_names_b0(mi_spectral):
    from mitsuba_ir.render.core import RenderError

    with pytest.raises(RenderError, match="b = 0"):
        render_scene(SCENES / "detec_mwir.xml", None, {"film_size": 64, "rho_spec": 0.0, "rho_diff": 0.0, "b": 0.05},
                     spp=1, bins=1)


@pytest.mark.slow
def test_cli_render_writes_exr_and_bad_input_exits_2(tmp_path):
    from tests._cli import EXE as exe
    out = tmp_path / "m.exr"
    p = subprocess.run([str(exe), "render", str(SCENES / "detec_lwir.xml"), "-o", str(out), "-D", "film_size=64",
                        "--spp", "2", "--bins", "2"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    img = read(out)
    assert img.radiance.shape == (2, 64, 64)
    assert img.attrs["mitsubaIR.band"] == "lwir" and img.attrs["mitsubaIR.fpaPixels"] == 256
    for args, msg in ((["-D", "rho_spec=0.9"], "> 1"), (["-D", "film_size=100"], "film_size"),
                      (["-D", "oops"], "name=value"), (["--bins", "0"], "bins")):
        bad = tmp_path / "bad.exr"
        p = subprocess.run([str(exe), "render", str(SCENES / "detec_lwir.xml"), "-o", str(bad), "--spp", "1", *args],
                           capture_output=True, text=True, timeout=300)
        assert p.returncode == 2, (args, p.stderr)
        assert msg in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
        assert not bad.exists() and not list(tmp_path.glob("*.part*"))


@pytest.mark.slow
def test_user_mesh_replaces_target(tmp_path, mi_spectral):
    import trimesh

    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    p = tmp_path / "box.stl"
    box.export(p)
    ply = geo.write_ply(geo.load_mesh(p), tmp_path / "box.ply")
    r = render_scene(SCENES / "detec_mwir.xml", None, {"film_size": 128, "mesh": str(ply)}, spp=4, bins=1)
    px_m = 2 * 8.42346667 / 128
    el = math.radians(EL)
    # unit cube, one face towards the observer: projected area cos(el) + sin(el)
    assert r.image.extra["A"].sum() * px_m**2 == pytest.approx(math.cos(el) + math.sin(el), rel=0.02)


def test_scene_info_reads_defaults():
    info = scene_info(SCENES / "detec_mwir.xml")
    assert info.fpa_pixels == 256 and info.oversampling == 4 and info.lo_m == pytest.approx(3.4e-6)
    assert scene_info(SCENES / "detec_mwir.xml", {"film_size": "512"}).oversampling == 2


@pytest.mark.slow
def test_exr_header_follows_the_layout_and_travels_to_other_readers(small_mwir_render, mi_spectral):
    """Fichet et al. 2021: emissiveUnits is the layout's string; our per-nm statement is separate; numbers are
    numbers; per-bin arrays are indexed scalars that mi.Bitmap keeps; no absolute local path in the header; the
    typed render header read back from the file equals the one the render made."""
    import dataclasses

    mi = mi_spectral
    from mitsuba_ir.io.spectral_exr import read

    out = small_mwir_render.path
    import OpenEXR

    f = OpenEXR.File(str(out))
    h = dict(f.header())
    assert h["emissiveUnits"] == "W.m^-2.sr^-1" and "nm^-1" in h["mitsubaIR.radianceUnits"]
    assert isinstance(h["mitsubaIR.bandLo_m"], float) and h["mitsubaIR.bandLo_m"] == pytest.approx(3.4e-6)
    assert not any(isinstance(v, str) and ("/work/" in v or "/tmp/" in v or "/root/" in v) for v in h.values())
    img = read(out)
    assert len(img.attrs["mitsubaIR.tauAtm"]) == 2 and len(img.attrs["mitsubaIR.binEdges_nm"]) == 3
    hdr, mem = img.header, small_mwir_render.image.header  # the file's header keeps floats as float32
    for f in dataclasses.fields(hdr):
        got, want = getattr(hdr, f.name), getattr(mem, f.name)
        assert (got == want) if isinstance(want, str) or want is None else got == pytest.approx(want, rel=1e-6), f.name
    assert hdr.version == 1 and hdr.band == "mwir"
    assert hdr.hotspot_film_px is not None and hdr.crop[2] > 0 and hdr.bins == 2
    # provenance: the software, when, where and the sampler; the command line without local paths
    assert hdr.software.startswith("mitsuba-ir ") and hdr.created_utc.endswith("+00:00") and hdr.sampler == "multijitter"
    assert hdr.host_cpu and hdr.command and "/tmp/" not in hdr.command and "/work/" not in hdr.command
    bmp = mi.Bitmap(str(out))  # part 0 of the two: the radiance (and A), the header
    meta = bmp.metadata()
    assert meta["mitsubaIR.tauAtm.1"] == pytest.approx(img.attrs["mitsubaIR.tauAtm"][1], rel=1e-6)
    assert bmp.channel_count() == hdr.bins + 1
    assert [p.name() for p in OpenEXR.File(str(out)).parts] == ["radiance", "layers"]
    names = [c.name for c in bmp.struct_()]
    for k, lam in enumerate(img.wavelength_m):
        np.testing.assert_array_equal(np.array(bmp)[..., names.index(channel_name(lam))], img.radiance[k])


def test_colour_science_reads_our_spectral_exr_identically(tmp_path):
    """colour-science's Fichet-2021 reader (OpenImageIO underneath; a test-only dependency) reads a rendered-layout
    file: the same wavelengths and, channel by channel, the same float32 values (difference 0.0), emissive."""
    colour = pytest.importorskip("colour")
    pytest.importorskip("OpenImageIO")
    lam = np.array([3.5e-6, 3.7e-6, 3.9e-6])
    cube = np.random.default_rng(1).random((3, 8, 9)).astype(np.float32) * 1e-4
    p = SpectralImage(lam, {"": cube}, {}, {"mitsubaIR.range_m": 15794.0, "mitsubaIR.tauAtm": [0.5, 0.6, 0.7]}
                      ).write(tmp_path / "c.exr")
    comps, spec = colour.io.read_spectral_image_Fichet2021(str(p), additional_data=True)
    wl, data = comps["S0"]
    assert spec.is_emissive and np.allclose(wl, lam * 1e9, rtol=0, atol=1e-9)
    ours = read(p)
    assert np.max(np.abs(np.moveaxis(np.asarray(data, np.float32), -1, 0) - ours.radiance)) == 0.0
    attrs = {a.name: a.value for a in spec.attributes}
    assert attrs["emissiveUnits"] == "W.m^-2.sr^-1" and attrs["mitsubaIR.tauAtm.2"] == pytest.approx(0.7)


def test_neyman_allocation_minimises_the_variance_at_equal_cost():
    """allocate_spp against a brute-force search over integer allocations of the same cost (3 passes), and the
    equal-variance, equal-cost case keeps the uniform spp."""
    import itertools

    from mitsuba_ir.render.core import allocate_spp

    v = {"emission": 9.0, "diffuse": 1.0, "specular": 0.04}
    c = {"emission": 0.2, "diffuse": 1.0, "specular": 1.0}
    n = allocate_spp(v, c, 16)
    budget = 16 * sum(c.values())
    cost = sum(c[k] * n[k] for k in n)
    assert cost == pytest.approx(budget, rel=0.05)
    best = min((sum(v[k] / x for k, x in zip(v, xs)), xs) for xs in itertools.product(range(1, 200), range(1, 60), range(1, 30))
               if sum(c[k] * x for k, x in zip(v, xs)) <= budget * 1.0 + 1e-9)
    got = sum(v[k] / n[k] for k in v)
    assert got <= best[0] * 1.05  # within rounding of the integer optimum
    assert allocate_spp({"a": 2.0, "b": 2.0}, {"a": 1.0, "b": 1.0}, 8) == {"a": 8, "b": 8}


def test_render_with_pass_allocation_records_it(mi_spectral, monkeypatch):
    """allocate=True: a pilot sets each pass's spp (header mitsubaIR.passSpp), the nominal cost is kept within
    rounding, the result is the same radiance within the noise (the image's sum, 2 %), and a seeded render with the
    allocation is reproducible bit for bit (the split uses fixed cost ratios, not the pilot's clock)."""
    r0 = render_scene(SCENES / "detec_mwir.xml", None, {"film_size": 256}, spp=8, bins=2)
    r1 = render_scene(SCENES / "detec_mwir.xml", None, {"film_size": 256}, spp=8, bins=2, allocate=True)
    r2 = render_scene(SCENES / "detec_mwir.xml", None, {"film_size": 256}, spp=8, bins=2, allocate=True)
    assert r2.image.attrs["mitsubaIR.passSpp"] == r1.image.attrs["mitsubaIR.passSpp"]
    np.testing.assert_array_equal(r2.image.radiance, r1.image.radiance)
    # and not by luck of similar timings: a clock that runs wildly does not move the split
    import itertools
    import time as _time

    ticks = itertools.count()
    monkeypatch.setattr(_time, "process_time", lambda: float(next(ticks)) ** 3)
    r3 = render_scene(SCENES / "detec_mwir.xml", None, {"film_size": 256}, spp=8, bins=2, allocate=True)
    assert r3.image.attrs["mitsubaIR.passSpp"] == r1.image.attrs["mitsubaIR.passSpp"]
    ps = dict(kv.split("=") for kv in r1.image.attrs["mitsubaIR.passSpp"].split(","))
    assert set(ps) == {"emission", "diffuse", "specular"} and all(int(v) >= 1 for v in ps.values())
    # (the emission pass is rendered twice, its pixels' variance from the pair: 2 x 8 samples per pixel)
    assert r0.image.attrs["mitsubaIR.passSpp"] == "emission=16,diffuse=8,specular=8"
    # a different split draws different samples: compare within the 8-spp noise
    a, b = (np.asarray(r.image.radiance, float).sum() for r in (r0, r1))
    assert b == pytest.approx(a, rel=2e-2)


@pytest.mark.slow
def test_closed_form_diffuse_layer_equals_the_rendered_one(mi_spectral):
    """closed_form_diffuse: (rho_d / pi)(tau E)(theta_n) per traced hit against the rendered diffuse pass of the same
    scene (64 spp): ratio of the means over covered pixels within 4 standard errors in every bin of both bands; the
    other layers unchanged; where it does not hold (b > 0) the pass is rendered and the header says why."""
    for band in ("mwir", "lwir"):
        ov = {"film_size": 512}
        r0 = render_scene(SCENES / f"detec_{band}.xml", None, ov, spp=64, bins=4, seed=3)
        r1 = render_scene(SCENES / f"detec_{band}.xml", None, ov, spp=64, bins=4, seed=3, closed_form_diffuse=True)
        assert "diffuse (closed form)" in r1.passes and r1.image.attrs["mitsubaIR.diffuseLayer"].startswith("closed form")
        A = r0.image.extra["A"] > 0.999
        d0 = r0.image.layers["diffuse"][:, A].astype(float)
        d1 = r1.image.layers["diffuse"][:, A].astype(float)
        rel = d1.mean(axis=1) / d0.mean(axis=1) - 1
        se = (d1 - d0).std(axis=1) / np.sqrt(A.sum()) / d0.mean(axis=1)
        assert np.all(np.abs(rel) < 4 * se) and np.all(se < 3e-3), (rel, se)
        np.testing.assert_array_equal(r1.image.layers["emission"], r0.image.layers["emission"])
    r = render_scene(SCENES / "detec_mwir.xml", None, {"film_size": 128, "b": 0.3, "rho_spec": 0.5}, spp=2, bins=1,
                     closed_form_diffuse=True)
    assert "diffuse" in r.passes and "b > 0" in r.image.attrs["mitsubaIR.diffuseLayer"]


def test_sampler_spp_is_the_count_the_sampler_takes(mi_spectral):
    """render.sampler_spp against Mitsuba's own multi-jittered sampler for every request 1..80 (it rounds up to a
    w x ceil(n/w) grid); passes get these counts, so no launch is silently rounded."""
    import mitsuba as mi

    from mitsuba_ir.kernel import sensors as R

    assert R.SAMPLER == "multijitter"
    for n in range(1, 81):
        s = mi.load_dict({"type": "multijitter", "sample_count": n})
        assert R.sampler_spp(n) == s.sample_count(), n
    r = render_scene(SCENES / "detec_mwir.xml", None, {"film_size": 256}, spp=10, bins=1)
    assert r.image.attrs["mitsubaIR.passSpp"] == "emission=24,diffuse=12,specular=12"  # emission: 2 renders of 12
