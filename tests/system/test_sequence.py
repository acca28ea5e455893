"""Frame sequences of the laser-heated target (mitsuba_ir.analysis.sequence): the fast fixed-geometry frames
against full renders of the same frame, independent seeded noise per frame, the outputs (CF netCDF, CSV, GIF)."""
import dataclasses

import numpy as np
import pytest

from mitsuba_ir.analysis import sequence as Q
from mitsuba_ir.report.sequence import write_all

SMALL = dict(frames=10, dwell_s=3.0, dt_s=0.1, spacing_m=0.02, length_m=0.6, spp=2, bins=2, oversampling=1,
             check_frames=(-1,), estimate_every=5)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sequence")
    spec = Q.load_spec(SMALL)
    res = Q.run_sequence(spec, out)
    res.files = write_all(res, spec, out)
    return out, res


@pytest.mark.slow
def test_fast_frames_agree_with_full_renders_within_their_monte_carlo_error(run):
    """The last frame (3 s, peak ~580 K) made by the fixed-geometry forward map against 3 full renders at 4x the
    samples through the camera: the hot-spot pixel within 4 combined standard errors (the checks' mean and the one
    render the fast path reuses) + 0.2 % and within 5 %; the bright pixels' rms difference within 4 rms standard errors;
    and a frame costs far less than a render: one fast frame of both bands <= 10 % of the render stage of one band
    (per frame, so that the bound does not depend on how many frames the spec asks for; a full render per frame
    would cost >= 100 %)."""
    _, res = run
    assert len(res.checks) == 2
    for c in res.checks:
        # 4 combined standard errors, plus 0.2 % for the forward map's own approximations (eps at the bin centre,
        # 16 fixed sub-samples per pixel; measured 0.11 % in the LWIR, where the Monte Carlo error is 0.03 %)
        assert abs(c["hot_fast_e"] - c["hot_full_e"]) <= 4 * c["hot_full_se_e"] + 2e-3 * c["hot_full_e"], c
        assert abs(c["hot_rel_diff"]) < 0.05 and c["bright_rms_rel_diff"] <= 4 * c["bright_rms_rel_se"] + 2e-3, c
    n_frames, n_bands = len(res.times_s), len(res.frames)
    assert res.cpu_s["frames"] / n_frames <= 0.1 * res.cpu_s["render"] / n_bands, res.cpu_s
    pk = res.peak_temperature_k
    assert np.all(np.diff(pk) > 0) and 450 < pk[-1] < 800


@pytest.mark.slow
def test_every_frame_has_its_own_noise_and_the_outputs_are_written(run):
    """Noisy frame - signal - dark charge, divided by the noise model's sigma: mean ~0, variance ~1 over the window, and
    uncorrelated between consecutive frames (|r| < 0.1); the netCDF follows CF with time in s; the GIF has one
    image per frame; summary.csv one row per frame with the hot-spot SNR rising as the spot heats."""
    import csv

    import xarray as xr
    from PIL import Image, ImageSequence

    from tests._cf import cf_problems

    out, res = run
    f = res.frames["mwir"]
    z = (f.frame - f.signal - f.dark_e) / f.noise  # the camera's frames hold the dark charge
    assert abs(z.mean()) < 0.05 and abs(z.var() - 1) < 0.1
    r = [np.corrcoef(z[i].ravel(), z[i + 1].ravel())[0, 1] for i in range(len(z) - 1)]
    assert max(abs(x) for x in r) < 0.1, r
    ds = xr.open_dataset(out / "sequence.nc")
    assert cf_problems(ds) == [] and ds["time"].attrs["units"] == "s" and ds.sizes["time"] == 10
    np.testing.assert_allclose(ds["signal_mwir"].values, f.signal, rtol=1e-12)
    assert sum(1 for _ in ImageSequence.Iterator(Image.open(out / "frames_mwir.gif"))) == 10
    # an EXR per frame and band: the same frame as the cube, at that frame's time, with the window's origin
    from mitsuba_ir.io.camera_exr import read_camera_exr

    assert len(list((out / "frames").glob("*.exr"))) == 20
    ch, hdr = read_camera_exr(out / "frames" / "lwir_0006.exr")
    np.testing.assert_allclose(ch["frame"], res.frames["lwir"].frame[6], rtol=1e-6)
    assert hdr.time_s == pytest.approx(res.times_s[6], rel=1e-6) and hdr.frame_index == 6 and hdr.band == "lwir"
    assert hdr.window_row0 == int(ds["row_lwir"].values[0])
    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert len(rows) == 10 and float(rows[-1]["mwir_hot_snr"]) > float(rows[0]["mwir_hot_snr"])
    # the thesis' estimator on the same frames: it sees the spot heat up (its bias is the thesis' own)
    th = res.thesis.t_eff_k
    assert np.all(np.isfinite(th)) and th[-1] > th[0] + 100 and "thesis_t_eff_k" in rows[0]


def test_bad_sequence_specs_name_the_problem(tmp_path):
    for spec, msg in (({"frames": 0}, "frames"), ({"nosuch": 1}, "unknown key"), ({"bands": ["uv"]}, "bands"),
                      ({"dwell_s": -1.0}, "dwell_s"), ({"check_frames": [20], "frames": 5}, "check_frames"),
                      ({"agc": "gamma"}, "agc")):
        with pytest.raises(ValueError, match=msg):
            Q.load_spec(spec)


@pytest.mark.slow
def test_the_absorbed_power_is_recovered_from_all_frames_jointly(run):
    """The heating model as the link between frames: one parameter (the laser power, the absorbed power alpha P
    scaling with it) fitted to every noisy frame of both bands (the issue's target: within 5 %; measured 0.04 %),
    with a reduced chi^2 near 1 (the noise model describes the frames) and a 1-sigma far below the 5 %."""
    _, res = run
    fit = Q.fit_absorbed_power(res, Q.load_spec(SMALL))
    assert abs(fit.power_w / fit.true_power_w - 1) < 0.05, fit
    assert abs(fit.chi2_per_pixel - 1) < 0.1 and fit.power_sigma_w < 0.01 * fit.true_power_w, fit
    assert abs(fit.power_w - fit.true_power_w) < 4 * fit.power_sigma_w, fit  # measured 3.1 sigma


@pytest.mark.slow
def test_the_joint_estimates_systematics_against_a_model_that_differs_from_the_truth(run):
    """Refits with the heating model's inputs off by -/+20 %: the absorbed power alpha P is what the frames fix, so
    an absorptivity off by a factor f moves the power to P / f exactly (half the spread P r / (1 - r^2), closed form)
    and leaves the peak where it was; a model with a higher conductivity, a thicker skin or a wider beam spreads
    or stores the heat and needs more power to make the same frames; the stated systematic is their quadrature sum
    and exceeds the camera's 1-sigma by far (the 35 kW +- 0.6 W of the default run held only the camera noise)."""
    _, res = run
    spec = Q.load_spec(SMALL)
    fit = Q.fit_absorbed_power(res, spec)
    sy = Q.power_fit_systematics(res, spec, fit, 0.2)
    r, p = 0.2, fit.power_w
    assert sy["systematic"]["absorptivity"]["power_w"] == pytest.approx(p * r / (1 - r * r), rel=2e-3)
    rows = {(x["param"], x["factor"]): x for x in sy["rows"]}
    assert abs(rows[("absorptivity", 1.2)]["peak_error_k"] - (fit.peak_temperature_k[-1]
                                                                 - res.peak_temperature_k[-1])) < 0.5
    for name in ("conductivity_w_m_k", "thickness_m", "beam_radius_m"):
        assert rows[(name, 1.2)]["power_error_w"] > 0 > rows[(name, 0.8)]["power_error_w"], (name, rows)
    total = np.sqrt(sum(v["power_w"] ** 2 for v in sy["systematic"].values()))
    assert sy["power_systematic_w"] == pytest.approx(total)
    assert sy["power_systematic_w"] > 10 * fit.power_sigma_w


def test_sequence_command_refuses_a_bad_spec_in_one_line(tmp_path):
    import subprocess

    from tests._cli import EXE as exe
    for text in ("frames: 0\n", "nosuch: 1\n", "frames: [1\n"):
        spec = tmp_path / "s.yaml"
        spec.write_text(text)
        p = subprocess.run([str(exe), "sequence", str(spec), "-o", str(tmp_path / "o")], capture_output=True,
                           text=True, timeout=120)
        assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, (text, p.stderr)
        assert not (tmp_path / "o" / "sequence.nc").exists()


@pytest.mark.slow
def test_the_joint_estimate_follows_the_peak_over_time(run):
    """The joint fit's T_peak(t) (the heating model at the fitted power) against the truth in every frame: within 4
    of its 1-sigma (one noise realisation, so the frames' errors are one draw: measured 3.1 sigma here, 0.2 sigma in
    the default sequence, |z| < 1.4 over four other seeds) and within 0.2 K, with a 1-sigma that grows with the rise."""
    _, res = run
    fit = Q.fit_absorbed_power(res, Q.load_spec(SMALL))
    est, sig = np.array(fit.peak_temperature_k), np.array(fit.peak_temperature_sigma_k)
    truth = res.peak_temperature_k
    assert np.all(np.abs(est - truth) <= 4 * sig) and np.all(np.abs(est - truth) < 0.2), (est - truth, sig)
    assert np.all(np.diff(sig) > 0) and sig[-1] < 5.0


def test_texel_coordinates_of_the_hits_are_the_meshs_own_uvs(tmp_path):
    """texture_coordinates (how the fast frames read a frame's texture at the render's hits) against the missile
    mesh's own UVs, read back with trimesh: every side vertex lands on its (u, v) texel position (the spot's
    symmetry would hide a mirrored axis from the frame checks)."""
    import trimesh

    from mitsuba_ir.config.scenario import DEFAULT as sc
    from mitsuba_ir.scene.builder import DetecConfig, write_scene_files

    cfg = DetecConfig(oversampling=1)
    write_scene_files(tmp_path, cfg)
    mesh = trimesh.load(tmp_path / cfg.mesh_file, process=False)
    side = np.abs(mesh.vertex_normals[:, 2]) < 0.5
    V, UV = mesh.vertices[side], mesh.visual.uv[side]
    inner = (UV[:, 0] > 1e-6) & (UV[:, 0] < 1 - 1e-6)  # off the duplicated seam (u = 0 and u = 1 are one place)
    shape = (1150, 314)
    rows, cols = Q.texture_coordinates(V[inner], sc.target_length_m, sc.hotspot_height_m, cfg.segments, shape)
    np.testing.assert_allclose((rows + 0.5) / shape[0], UV[inner, 1], atol=1e-9)
    np.testing.assert_allclose((cols + 0.5) / shape[1], UV[inner, 0], atol=1e-6)


@pytest.mark.slow
def test_per_frame_retrievals_follow_the_heating_spot(run):
    """The parametric and the inverse method on frames 5 and 10 (1.5 s and 3 s: peaks 459 K and 613 K): the inverse
    method (no shape assumed) within 3 of its 1-sigma of the truth, its smoothness chosen by the evidence (inside
    the search range, larger for the hotter, steeper spot) with a data misfit of ~1 per pixel; the parametric
    heated-spot law within 1.5 % and within 2.5 of its stated 1-sigma (the Gaussian law stood at 2.6 and 5.8 sigma
    here: the heated spot is not a Gaussian), its misfit ~1 per degree of freedom; both follow the rise;
    estimates.csv and the netCDF hold them."""
    import csv

    import xarray as xr

    out, res = run
    e = res.estimates
    assert e.frames == [4, 9] and e.methods == ["parametric", "inverse"]
    truth = res.peak_temperature_k[e.frames]
    inv, par = e.inverse, e.parametric
    err = np.array(inv["peak_temperature_k"]) - truth
    assert np.all(np.abs(err) <= 3 * np.array(inv["peak_sigma_k"])), (err, inv["peak_sigma_k"])
    assert np.all(np.array(inv["peak_sigma_k"]) < 0.2 * (truth - 300.0)), inv["peak_sigma_k"]
    # the texels' resolution bound, from the parametric fit's spot: the hottest texel reads at most that far low
    dfc = np.array(inv["resolution_deficit_k"])
    assert np.all(dfc > 0) and np.all(err >= -(dfc + 2 * np.array(inv["peak_sigma_k"]))), (err, dfc)
    s = inv["smoothness_k"]
    assert 1.0 * 1.3 < s[0] < s[1] < 1000.0 / 1.3, s
    assert all(0.9 < c < 1.05 for c in inv["chi2_data_per_pixel"]), inv["chi2_data_per_pixel"]
    assert np.all(np.abs(np.array(par["peak_temperature_k"]) / truth - 1) < 0.015), (par["peak_temperature_k"], truth)
    perr = np.array(par["peak_temperature_k"]) - truth
    assert np.all(np.abs(perr) <= 2.5 * np.array(par["peak_sigma_k"])), (perr, par["peak_sigma_k"])
    assert all(0.9 < c < 1.1 for c in par["chi2_per_dof"]), par["chi2_per_dof"]
    for m in (inv, par):
        assert m["peak_temperature_k"][1] > m["peak_temperature_k"][0] + 100
        assert all(abs(x - 0.5) < 0.01 for x in m["emissivity"]), m["emissivity"]
    rows = list(csv.DictReader(open(out / "estimates.csv")))
    assert [int(r["frame"]) for r in rows] == [4, 9]
    np.testing.assert_allclose([float(r["inverse_peak_k"]) for r in rows], inv["peak_temperature_k"], rtol=1e-8)
    np.testing.assert_allclose([float(r["inverse_resolution_deficit_k"]) for r in rows], dfc, rtol=1e-8)
    ds = xr.open_dataset(out / "sequence.nc")
    np.testing.assert_allclose(ds["parametric_peak_temperature_k"].values, par["peak_temperature_k"], rtol=1e-12)
    np.testing.assert_allclose(ds["inverse_resolution_deficit_k"].values, dfc, rtol=1e-12)
    assert ds["estimate_time"].attrs["units"] == "s"


@pytest.mark.slow
def test_line_of_sight_jitter_moves_the_image_on_the_fpa(run):
    """A frame's line-of-sight offset (the camera operator's phase ramp): a whole-FPA-pixel offset is the unshifted
    frame moved by that many rows and columns (interior pixels, to 1e-9 of the peak); a half-pixel offset keeps the
    signal above the background and moves its centroid by half a pixel; the drawn offsets' rms is the spec's angle x
    range / the object-plane pixel."""
    from mitsuba_ir.config.scenario import DEFAULT as sc

    _, res = run
    b = res.bands["mwir"]
    os_ = float(b.img.header.oversampling)
    k = int(np.argmax(res.heat.times_s))
    tex = Q.frame_textures(res.heat, [k], sc, res.segments)
    s0 = Q.frame_signals(b, tex, [k])[0]
    s1 = Q.frame_signals(b, tex, [k], [(1 * os_, -2 * os_)])[0]  # one FPA row down, two columns left
    np.testing.assert_allclose(s1[4:-3, 3:-4], s0[3:-4, 5:-2], rtol=0, atol=1e-9 * s0.max())
    half = Q.frame_signals(b, tex, [k], [(0.5 * os_, 0.0)])[0] - b.op.s_bg
    base = s0 - b.op.s_bg
    assert half.sum() == pytest.approx(base.sum(), rel=2e-4)  # (the PSF wings at the window edges: 2.6e-5)
    rows = np.arange(base.shape[0])[:, None]
    assert (half * rows).sum() / half.sum() - (base * rows).sum() / base.sum() == pytest.approx(0.5, abs=0.01)
    spec = Q.SequenceSpec(frames=4000, los_jitter_urad=5.0)
    sh = Q.los_shifts(spec, sc, b.img)
    want = 5e-6 * b.img.header.range_m / b.img.header.object_plane_pixel_m
    assert np.std(sh) == pytest.approx(want, rel=0.03) and abs(np.corrcoef(sh[:, 0], sh[:, 1])[0, 1]) < 0.05


@pytest.mark.slow
def test_a_real_arrays_frames_after_nuc_carry_their_stated_noise_and_give_the_power(run):
    """The 14-bit presets' arrays on the sequence's frames (spec ``presets``): each frame's raw codes on the window,
    the NUC applied, converted back to electrons; the pulls (frame - dark - signal) / noise over the trusted,
    unsaturated pixels of both bands have mean 0 and unit scatter (the stated noise holds the residual fixed pattern
    and the quantisation); the laser power fitted to those frames is the truth within 4 of its 1-sigma with a
    reduced chi^2 near 1."""
    import copy

    _, res = run
    spec = Q.load_spec({**SMALL, "presets": {"mwir": "mwir_insb_14bit", "lwir": "lwir_mct_14bit"}})
    real = copy.copy(res)
    real.frames = {}
    for ib, (band, b) in enumerate(res.bands.items()):
        f = Q._noisy_frames(b.op.model, res.frames[band].signal, spec, ib, b, band, None)
        used = Q._used_pixels(f)
        z = ((f.frame - f.dark_e - f.signal) / f.noise)[used]
        assert abs(z.mean()) < 0.05 and np.std(z) == pytest.approx(1.0, abs=0.05), (band, z.mean(), np.std(z))
        assert np.all(f.conversion_var > 0) and (~f.good).any() and np.all(np.isfinite(f.frame))
        assert np.all(f.noise >= res.frames[band].noise * (1 - 1e-12) - 1e-9)
        real.frames[band] = f
    fit = Q.fit_absorbed_power(real, spec)
    assert abs(fit.power_w - fit.true_power_w) < 4 * fit.power_sigma_w, fit
    assert abs(fit.chi2_per_pixel - 1) < 0.1, fit
    # the spec's readout fields on top of the presets: a 12-bit ADC and 2 % dead pixels; the pulls still unit (the
    # stated noise holds the coarser quantisation: the frames' noise is below one code, so the NUC views' rounding
    # is a bias per pixel that averaging does not remove -- without it in the stated variance the pulls' scatter was
    # 1.19), the dead pixels left out, and the conversion's variance grown by at least the frame's own quantisation
    # 1/12 (LSB_12^2 - LSB_14^2) and at most twice it (the two views' share, each at most 1/12 LSB^2, weighted)
    coarse = Q.load_spec({**SMALL, "presets": spec.presets, "readout": {"adc_bits": 12, "dead_pixel_rate": 0.02}})
    b = res.bands["mwir"]
    f12 = Q._noisy_frames(b.op.model, res.frames["mwir"].signal, coarse, 0, b, "mwir", None)
    used = Q._used_pixels(f12)
    z = ((f12.frame - f12.dark_e - f12.signal) / f12.noise)[used]
    assert abs(z.mean()) < 0.05 and np.std(z) == pytest.approx(1.0, abs=0.05), (z.mean(), np.std(z))
    assert 0.01 < float(np.mean(~f12.good)) < 0.05
    p, ro = spec.band_readout("mwir")
    m = b.op.model
    k14 = dataclasses.replace(m, readout=ro, scenario=dataclasses.replace(m.scenario, **p.scenario)).digital.dn_per_e
    grown = float(np.mean(f12.conversion_var - real.frames["mwir"].conversion_var))
    assert 1.0 < grown / ((1 / 12) * ((4 / k14) ** 2 - (1 / k14) ** 2)) < 2.0, grown
