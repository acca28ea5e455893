"""Registered per-frame retrievals of a sequence with line-of-sight jitter (mitsuba_ir.analysis.sequence_estimates):
the frame's offset on the focal plane is fitted with the spot; the offsets come out as drawn, the peaks as the
heating model's, where the unregistered fit (the render's line of sight assumed) fails."""
import csv
import dataclasses

import numpy as np
import pytest

from mitsuba_ir.analysis import sequence as Q
from mitsuba_ir.analysis import sequence_estimates as E
from mitsuba_ir.report.sequence import write_all

JITTER = dict(frames=10, dwell_s=3.0, dt_s=0.1, spacing_m=0.02, length_m=0.6, spp=2, bins=2, oversampling=1,
              check_frames=(-1,), estimate_every=5, los_jitter_urad=5.0)


@pytest.fixture(scope="module")
def jittered(tmp_path_factory):
    out = tmp_path_factory.mktemp("sequence_jitter")
    spec = Q.load_spec(JITTER)
    res = Q.run_sequence(spec, out)
    res.files = write_all(res, spec, out)
    return out, spec, res


@pytest.mark.slow
def test_the_registered_model_at_zero_offset_is_the_unregistered_one(jittered):
    """S_bg + O[P + tau((eps/eps0) E + r R)] at offset 0 equals S_const + tau((eps/eps0) O[E] + r O[R]) (the camera
    operator is linear), for a spot other than the truth and an emissivity other than the scene's."""
    _, _, res = jittered
    reg, plain = E.sequence_problem(res, registered=True), E.sequence_problem(res)
    theta = plain.initial_guess()
    theta[0], theta[5] = 700.0, 0.45
    r0 = plain.residuals(theta)
    np.testing.assert_allclose(reg.residuals(np.concatenate([theta, [0.0, 0.0]])), r0, rtol=1e-9,
                               atol=1e-9 * np.abs(r0).max())
    assert reg.law.params[-2:] == E.REGISTRATION_PARAMS and len(reg.law.bounds[0]) == len(reg.law.params)
    # a whole FPA pixel of offset moves the model by one pixel (oversampling 1 here: render px = FPA px)
    moved = reg.residuals(np.concatenate([theta, [1.0, 0.0]]))
    assert np.sum(moved ** 2) != pytest.approx(np.sum(r0 ** 2), rel=1e-3)


@pytest.mark.slow
def test_registered_retrievals_find_the_offsets_and_the_peak_where_unregistered_fail(jittered):
    """Frames 5 and 10 (1.5 and 3 s) with 5 urad rms of jitter (1.3 FPA pixels at the default engagement): the
    fitted offsets within 0.01 FPA pixel of the drawn ones (measured <= 3e-3), the peaks within 2.5 % and 3 of their
    stated 1-sigma, chi^2 / dof ~1; the same frames fitted on the render's line of sight (register_frames false)
    do not fit (chi^2 / dof 12 and 2.7, the second frame's offset a third of a pixel); the offsets in estimates.csv
    and sequence.nc."""
    import xarray as xr

    out, spec, res = jittered
    e = res.estimates
    assert e.frames == [4, 9]
    os_ = float(res.bands["mwir"].img.header.oversampling)
    truth = res.peak_temperature_k[e.frames]
    p = e.parametric
    for j, i in enumerate(e.frames):
        drawn = np.asarray(res.los_shift_px[i], float) / os_
        assert np.hypot(*drawn) > 0.3  # a real offset (this seed's)
        assert abs(p["los_row_fpa_px"][j] - drawn[0]) < 0.01 and abs(p["los_col_fpa_px"][j] - drawn[1]) < 0.01, (
            p["los_row_fpa_px"][j], p["los_col_fpa_px"][j], drawn)
    err = np.array(p["peak_temperature_k"]) - truth
    assert np.all(np.abs(err) < 0.025 * truth) and np.all(np.abs(err) <= 3 * np.array(p["peak_sigma_k"])), (
        err, p["peak_sigma_k"])
    assert all(0.9 < c < 1.1 for c in p["chi2_per_dof"]), p["chi2_per_dof"]
    plain = E.estimate_frames(res, dataclasses.replace(spec, register_frames=False), ["parametric"]).parametric
    assert "los_row_fpa_px" not in plain
    assert all(c > 2 for c in plain["chi2_per_dof"]), plain["chi2_per_dof"]
    rows = list(csv.DictReader(open(out / "estimates.csv")))
    np.testing.assert_allclose([float(r["parametric_los_row_fpa_px"]) for r in rows], p["los_row_fpa_px"], rtol=1e-8)
    ds = xr.open_dataset(out / "sequence.nc")
    np.testing.assert_allclose(ds["parametric_los_offset_col_px"].values, p["los_col_fpa_px"], rtol=1e-12)
    assert ds["parametric_los_offset_col_px"].attrs["units"] == "1"


def test_register_frames_is_a_boolean_of_the_spec():
    with pytest.raises(ValueError, match="register_frames"):
        Q.load_spec({"register_frames": "sometimes"})
    assert Q.load_spec({"register_frames": False}).register_frames is False
    assert Q.SequenceSpec().register_frames is True


@pytest.mark.slow
def test_the_shifted_operator_moves_the_scene_as_the_frames_phase_ramp(jittered):
    """CameraOperator.shifted (the offset in the kernel, which the texel maps inherit) against the operator's own
    phase ramp on its output (how the frames were made; the sequence's kernels reach the frames' largest offset
    further, ``kernel_margin_px``: without it the moved frames missed the kernel's tail, 0.3 % at the window's edge):
    a whole-pixel offset to 1e-12, fractional ones to 1e-5 of the peak (1e-3 of its shot noise)."""
    _, _, res = jittered
    b = res.bands["mwir"]
    x = b.f0 + b.g.emission(np.full(len(b.g.p), 600.0))
    for d in ((2.0, -3.0), (0.5, 0.0), (1.3, -2.7)):
        a, c = b.op(x, shift_px=d), b.op.shifted(d)(x)
        tol = 1e-12 if float(d[0]).is_integer() and float(d[1]).is_integer() else 1e-5
        np.testing.assert_allclose(c, a, rtol=0, atol=tol * np.abs(a).max())
    assert b.op.shifted((0.0, 0.0)).window == b.op.window


@pytest.mark.slow
def test_the_registered_inverse_method_follows_the_moving_frames(jittered):
    """The inverse method with each frame's texel map built for its fitted offset: the peaks within 3 of their
    1-sigma (unregistered, frame 5 misses by 49 K at 1.2 sigma of a 41 K sigma: the jitter blurs the texels' view)."""
    _, spec, res = jittered
    e = res.estimates
    assert e.methods == ["parametric", "inverse"]
    truth = res.peak_temperature_k[e.frames]
    inv = e.inverse
    err = np.array(inv["peak_temperature_k"]) - truth
    assert np.all(np.abs(err) <= 3 * np.array(inv["peak_sigma_k"])), (err, inv["peak_sigma_k"])
    assert abs(err[0]) < 0.02 * truth[0], err
    plain = E.estimate_frames(res, dataclasses.replace(spec, register_frames=False), ["inverse"]).inverse
    assert abs(plain["peak_temperature_k"][0] - truth[0]) > 2 * abs(err[0]) + 10.0, (plain["peak_temperature_k"], err)


@pytest.mark.slow
def test_offsets_beyond_the_registrations_search_are_warned_of(jittered):
    """Offsets beyond +- REGISTRATION_LIMIT_FPA_PX: one RuntimeWarning naming how far they reach (the frames are the
    simulator's; a retrieval there would start outside its search)."""
    _, spec, res = jittered
    far = dataclasses.replace(res, los_shift_px=np.asarray(res.los_shift_px) * 0 + 6.0)
    with pytest.warns(RuntimeWarning, match=r"reach 6.0 FPA pixels, beyond the registered retrieval's \+-4"):
        E.estimate_frames(far, dataclasses.replace(spec, estimate_every=10), ["parametric"])


@pytest.mark.slow
def test_registered_retrievals_follow_a_lagging_and_biased_tracker(tmp_path):
    """A target climbing at constant range (4.5e-3 rad/s of line-of-sight rate) tracked 1 ms late and 4 / -3 urad off:
    the frames move by the tracker's offset (the rate x the lag ahead, plus the bias: ~2 FPA px) and the registered
    fits find it within 0.01 FPA pixel, the peaks within 2.5 % and 3 of their stated 1-sigma."""
    from mitsuba_ir.analysis.sequence_geometry import los_rate_fpa

    spec = Q.load_spec({**{k: v for k, v in JITTER.items() if k != "los_jitter_urad"}, "atmosphere": "shipped",
                        "trajectory": {"target_altitude_m": [13900.0, 14000.0]}, "tracking_lag_s": 1e-3,
                        "tracking_bias_urad": [4.0, -3.0]})
    res = Q.run_sequence(spec, tmp_path)
    h = res.bands["mwir"].img.header
    os_ = float(h.oversampling)
    ifov = float(h.object_plane_pixel_m) * os_ / float(h.range_m)  # [rad per FPA px]
    rate = los_rate_fpa(spec, Q.DEFAULT)
    assert np.all(np.abs(rate[:, 1]) > 4e-3)
    e, p = res.estimates, res.estimates.parametric
    truth = res.peak_temperature_k[e.frames]
    for j, i in enumerate(e.frames):
        want = (rate[i] * 1e-3 + [4e-6, -3e-6])[::-1] / ifov  # (rows, cols) [FPA px]
        np.testing.assert_allclose(np.asarray(res.los_shift_px[i]) / os_, want, rtol=1e-9)
        assert np.hypot(*want) > 1.0
        assert abs(p["los_row_fpa_px"][j] - want[0]) < 0.01 and abs(p["los_col_fpa_px"][j] - want[1]) < 0.01, (
            p["los_row_fpa_px"][j], p["los_col_fpa_px"][j], want)
    err = np.array(p["peak_temperature_k"]) - truth
    assert np.all(np.abs(err) < 0.025 * truth) and np.all(np.abs(err) <= 3 * np.array(p["peak_sigma_k"])), (
        err, p["peak_sigma_k"])
    assert all(0.8 < c < 1.25 for c in p["chi2_per_dof"]), p["chi2_per_dof"]


@pytest.mark.slow
def test_a_frame_whose_fit_fails_is_left_out_and_the_others_are_kept(jittered, monkeypatch):
    """A fit that raises (seen: a faint frame at 36 km whose start left the radiance tables' range) drops its frame
    from every method's estimates with a warning naming it; the other frames' estimates are those of the whole run;
    when every frame fails the retrievals fail as one."""
    _, spec, res = jittered
    real, calls = E.fit_parametric, []

    def flaky(P, x0=None, **k):
        calls.append(1)
        if len(calls) == 2:  # the second estimated frame's
            raise ValueError("temperature outside (20.0, 6000.0) K (or not finite): 14.4 .. 904.2")
        return real(P, x0=x0, **k)

    monkeypatch.setattr(E, "fit_parametric", flaky)
    with pytest.warns(RuntimeWarning, match=r"frame 9 \(3 s\): parametric retrieval failed \(temperature outside"):
        e = E.estimate_frames(res, spec)
    assert e.frames == [4] and e.time_s == [float(res.times_s[4])]
    for m in ("parametric", "inverse"):
        got, whole = e.method(m), res.estimates.method(m)
        assert all(len(v) == 1 for k, v in got.items() if k != "texel_m"), (m, got)
        np.testing.assert_allclose(got["peak_temperature_k"][0], whole["peak_temperature_k"][0], rtol=1e-6)

    def broken(*a, **k):
        raise np.linalg.LinAlgError("singular matrix")

    monkeypatch.setattr(E, "fit_parametric", broken)
    with pytest.raises(ValueError, match=r"every estimated frame's retrieval failed; frame 4: parametric retrieval "
                                         r"failed \(singular matrix\)"):
        E.estimate_frames(res, spec, ["parametric"])
