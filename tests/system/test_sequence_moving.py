"""A moving sequence (spec ``trajectory:``; mitsuba_ir.analysis.sequence_geometry): a still trajectory reproduces the
still sequence; a receding target's hot-spot signal follows tau(R) / R^2 (its total over the window, the energy
the aperture collects, in every geometry block against an independent quadrature of LOWTRAN7's transmittance);
the per-frame geometry in sequence.nc and the frames' headers."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import constants as C

from mitsuba_ir.analysis import sequence as Q
from mitsuba_ir.analysis.sequence_geometry import block_scenario
from mitsuba_ir.config.scenario import DEFAULT
from mitsuba_ir.io.atmospheres import atmosphere_for
from mitsuba_ir.report.sequence import write_all

SMALL = dict(frames=4, dwell_s=3.0, dt_s=0.1, spacing_m=0.02, length_m=0.6, spp=2, bins=2, oversampling=1,
             check_frames=[], estimate_every=0, frame_exrs=True)
R0, H0 = DEFAULT.slant_range_m, DEFAULT.target_altitude_m


@pytest.mark.slow
def test_a_still_trajectory_reproduces_the_still_sequence(tmp_path):
    """The scenario's own engagement as a trajectory (one geometry block, the shipped atmosphere): the frames' mean
    signals those of the sequence without one, to 1e-3 of the window's peak (Table 4.1's range, 15794 m, and the one
    its altitudes and ground range give, 15794.27 m, differ by 1.7e-5: the image scale by as much)."""
    still = Q.run_sequence(Q.load_spec(SMALL), tmp_path / "a")
    moving = Q.run_sequence(Q.load_spec({**SMALL, "trajectory": {"range_m": R0}, "atmosphere": "shipped"}),
                            tmp_path / "b")
    assert len(moving.blocks) == 1
    for band in SMALL.get("bands", ("mwir", "lwir")):
        a, b = still.frames[band].signal, moving.frames[band].signal
        assert a.shape == b.shape
        assert np.max(np.abs(a - b)) <= 1e-3 * np.max(a), band
        assert np.max(np.abs(a - b)) > 0 or np.array_equal(a, b)


def _planck(lam, t):
    return 2 * C.h * C.c ** 2 / lam ** 5 / np.expm1(C.h * C.c / (lam * C.k * t))


@pytest.fixture(scope="module")
def receding(tmp_path_factory):
    """Two frames 1.5x apart in range (15.8 and 23.7 km) at the same elevation (the altitude in proportion), each its
    own geometry block, the atmosphere of each block's path from LOWTRAN7, one spectral bin, 16 x 16 sub-samples
    per pixel (4 x 4 leave 0.8 % in the heated stretch's projected area at a step of its temperature)."""
    out = tmp_path_factory.mktemp("receding")
    spec = Q.load_spec({**SMALL, "frames": 2, "bins": 1, "n_sub": 16,
                        "trajectory": {"range_m": [0.5 * R0, 1.5 * R0], "target_altitude_m": [0.5 * H0, 1.5 * H0]}})
    res = Q.run_sequence(spec, out)
    res.files = write_all(res, spec, out)
    return out, spec, res


@pytest.mark.slow
def test_a_receding_targets_hot_spot_signal_follows_tau_over_range_squared(receding):
    """The heated stretch at one temperature (1000 K) against the body's (300 K): the excess electrons the aperture
    collects, frame 1 over frame 0, = (R0 / R1)^2 x int tau_1 (B_h - B_b) / int tau_0 (B_h - B_b) over the band, each
    tau the block's own path's LOWTRAN7 transmittance, integrated here on 4001 wavelengths (the render reads it on
    its 33-point grid), to 2e-3; the atmosphere alone moves the ratio by 0.33 % (MWIR) and 3 % (LWIR)."""
    _, spec, res = receding
    g = res.geometry
    assert len(res.blocks) == 2 and list(res.blocks.block) == [0, 1]
    tex = Q.frame_textures(res.heat, [0], DEFAULT, res.segments)[0]
    hot, body = np.full_like(tex, 1000.0), np.full_like(tex, DEFAULT.body_temperature_k)
    for band in ("mwir", "lwir"):
        b = DEFAULT.bands[band]
        lam = np.linspace(b.lo_m, b.hi_m, 4001)
        excess, quad = [], []
        for j in range(2):
            setup = res.block_bands[j][band]
            f_hot, f_body = Q.frame_fields(setup, {0: hot, 1: body}, [0, 1])
            # the electrons the aperture collects from the excess (the camera's MTF(0) = 1: all of them, wherever the
            # blur puts them; a window of FPA pixels holds a share of them that depends on its margin)
            excess.append(float(np.sum(setup.op.c * np.sum(f_hot - f_body, axis=(1, 2)))))
            tau = atmosphere_for("engagement", block_scenario(g, j, DEFAULT)).transmittance(lam)
            quad.append(np.trapezoid(tau * (_planck(lam, 1000.0) - _planck(lam, DEFAULT.body_temperature_k)), lam))
        want = (g.range_m[0] / g.range_m[1]) ** 2 * quad[1] / quad[0]
        assert excess[1] / excess[0] == pytest.approx(want, rel=2e-3), (band, excess, want)
        assert abs(want / (g.range_m[0] / g.range_m[1]) ** 2 - 1) > 3e-3  # tau(R) matters at this precision


@pytest.mark.slow
def test_the_frames_geometry_is_in_the_netcdf_and_each_frames_header(receding):
    import xarray as xr

    from mitsuba_ir.io.camera_exr import read_camera_exr

    out, spec, res = receding
    with xr.open_dataset(out / "sequence.nc") as ds:
        for name in ("range_m", "elevation_deg", "aspect_deg"):
            assert ds[name].dims == ("time",)
            np.testing.assert_allclose(ds[name].values, getattr(res.geometry, name), rtol=1e-12)
        assert ds["range_m"].attrs["units"] == "m" and list(ds["geometry_block"].values) == [0, 1]
    hdr = read_camera_exr(out / "frames" / "mwir_0001.exr")[1]
    assert hdr.range_m == pytest.approx(res.geometry.range_m[1], rel=1e-6) and hdr.geometry_block == 1
    assert hdr.elevation_deg == pytest.approx(DEFAULT.elevation_deg, abs=1e-4)


@pytest.mark.slow
def test_each_frame_is_its_own_blocks_forward_map(receding):
    """Frame j's mean signals are block j's render through the forward map at frame j's texture (not another
    block's: the two differ by the 1.5x range)."""
    _, spec, res = receding
    heat, frame_k = Q.heat_frames(spec, DEFAULT)
    tex = Q.frame_textures(heat, frame_k, DEFAULT, res.segments)
    for band in ("mwir", "lwir"):
        for j in range(2):
            own = Q.frame_signals(res.block_bands[j][band], tex, [frame_k[j]])[0]
            other = Q.frame_signals(res.block_bands[1 - j][band], tex, [frame_k[j]])[0]
            np.testing.assert_allclose(res.frames[band].signal[j], own, rtol=1e-12)
            assert np.max(np.abs(other - own)) > 1e-2 * np.max(own - np.median(own))


@pytest.mark.slow
def test_the_power_fit_over_a_moving_sequence_uses_each_frames_block(tmp_path):
    """The joint power fit on a receding sequence (8 frames, 15.8 -> 17.8 km, a block per frame): the spec's power
    within 4 sigma and 5 %, chi^2 per pixel ~1 (the fit's model of every frame its own block's; with the first
    block's for all, the receding frames' smaller image misfits by far)."""
    spec = Q.load_spec({**SMALL, "frames": 8, "frame_exrs": False,
                        "trajectory": {"range_m": [R0, 1.125 * R0], "target_altitude_m": [H0, 1.125 * H0]}})
    res = Q.run_sequence(spec, tmp_path)
    assert len(res.blocks) > 1
    fit = Q.fit_absorbed_power(res, spec)
    assert abs(fit.power_w / fit.true_power_w - 1) < 0.05, fit
    assert abs(fit.power_w - fit.true_power_w) < 4 * fit.power_sigma_w, fit
    assert abs(fit.chi2_per_pixel - 1) < 0.1, fit


@pytest.mark.slow
def test_a_step_staring_camera_smears_the_target_by_its_line_of_sight_rate(tmp_path):
    """A climbing target (the line of sight rises ~10 mrad/s: a 2.4 px smear in 1 ms): with ``camera_pointing:
    step_stare`` each block's camera carries its reference frame's rate; every frame's excess over the background,
    summed over the window, is the tracking camera's (a smear moves light, it does not make or lose it) within
    1e-3, and the hot pixel is dimmer."""
    from mitsuba_ir.analysis.sequence_geometry import los_rate_fpa

    base = {**SMALL, "bands": ["mwir"], "frame_exrs": False, "geometry_tolerance_px": 1.0,
            "trajectory": {"range_m": [15e3, 16e3], "target_altitude_m": [13.0e3, 14.5e3]}}
    track = Q.run_sequence(Q.load_spec(base), tmp_path / "t")
    spec = Q.load_spec({**base, "camera_pointing": "step_stare"})
    stare = Q.run_sequence(spec, tmp_path / "s")
    rate = los_rate_fpa(spec, DEFAULT)
    for j, r in enumerate(stare.blocks.reference):
        op = stare.block_bands[j]["mwir"].op
        assert op.model.motion.los_rate_rad_s == pytest.approx(tuple(rate[r]), rel=1e-12)
        assert track.block_bands[0]["mwir"].op.model.motion is None
    a, b = track.frames["mwir"].signal, stare.frames["mwir"].signal
    bg = track.block_bands[0]["mwir"].op.s_bg
    assert a.shape == b.shape
    for i in range(len(a)):
        assert np.sum(b[i] - bg) == pytest.approx(np.sum(a[i] - bg), rel=1e-3), i
        assert b[i].max() < 0.99 * a[i].max(), i
