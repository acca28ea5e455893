"""The line of sight's motion during a frame (camera/temporal.py, config/motion.py) against closed forms and
independent computations: a smeared point source is the average of its sub-frame images (a box of length
rate x tau), the PSD's split adds up to its integral and matches the sinc^2 integral's closed form (Si) and a Monte
Carlo record averaged over exposures, a rolling shutter leans a vertical line by rate x f x row time per row."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.special import sici

from mitsuba_ir.camera import temporal as T
from mitsuba_ir.camera.model import CameraModel
from mitsuba_ir.camera.pipeline import CameraOptions, run_camera
from mitsuba_ir.config.motion import Motion
from mitsuba_ir.config.optics import Optics
from mitsuba_ir.config.scenario import DEFAULT
from tests._images import uniform_image

F = DEFAULT.optics().focal_length_m
STILL_OPTICS = Optics(turbulence="none")  # diffraction only: a compact PSF, band-limited below the render grid's


def _point_image(n=128, os_=4, at=(64, 40)):
    img = uniform_image(300.0, 1.0, "mwir", os_=os_, n=n)
    img.radiance[:, at[0], at[1]] *= 2000.0
    return img


def _sinc2_integral(x):
    """int_0^x sinc^2(u) du in closed form: Si(2 pi x)/pi - sin^2(pi x)/(pi^2 x)."""
    return sici(2 * np.pi * x)[0] / np.pi - np.sin(np.pi * x) ** 2 / (np.pi**2 * x)


def test_a_smeared_point_source_is_the_average_of_its_sub_frame_images():
    # rate x f x tau = 20 render pixels (5 FPA pixels) along x; the independent computation: 21 still frames of the
    # point source moved one render pixel at a time along the path (sub-frame samples, trapezoid weights), each a
    # separate still image through the camera without motion
    tau, os_ = 1e-3, 4
    dx = 25e-6 / os_
    a_m = 20 * dx
    img = _point_image(os_=os_)
    smear = run_camera(img, "insb", tau, optics=STILL_OPTICS, motion=Motion((a_m / (F * tau), 0.0)))
    assert smear.header.smear_m == pytest.approx(a_m, rel=1e-12)
    subs = []
    for j in range(21):  # trapezoid over the box: the end samples half weight
        im = _point_image(os_=os_, at=(64, 30 + j))
        w = 0.5 if j in (0, 20) else 1.0
        subs.append(w * run_camera(im, "insb", tau, optics=STILL_OPTICS).signal_e)
    avg = np.sum(subs, axis=0) / 20.0
    bg = float(np.median(smear.signal_e))
    peak = float(smear.signal_e.max() - bg)
    assert np.abs(smear.signal_e - avg).max() < 0.01 * peak
    # the box's length: the row through the source is flat over the smear and drops to half at its ends
    row = smear.signal_e[16] - bg
    assert np.count_nonzero(row > 0.5 * row.max()) == pytest.approx(a_m / 25e-6, abs=1)
    # energy and centroid kept (the OTF is 1 at 0 and real; what differs is the diffraction wings that leave the
    # 32-pixel frame: 5e-5 of the energy)
    still = run_camera(_point_image(os_=os_, at=(64, 40)), "insb", tau, optics=STILL_OPTICS).signal_e - bg
    x = np.arange(row.size)
    assert (smear.signal_e - bg).sum() == pytest.approx(still.sum(), rel=2e-4)
    assert (row * x).sum() / row.sum() == pytest.approx((still[16] * x).sum() / still[16].sum(), abs=1e-3)


def test_the_smear_mtf_is_the_boxs_transform():
    a = 37e-6
    nu = np.linspace(0, 1e5, 7)
    x = np.linspace(-a / 2, a / 2, 200001)
    box = np.array([np.trapezoid(np.cos(2 * np.pi * f * x), x) / a for f in nu])
    np.testing.assert_allclose(T.smear_mtf(nu, 0 * nu, a, 0.0), box, atol=1e-9)
    # along the motion only: a frequency across it sees no smear
    np.testing.assert_allclose(T.smear_mtf(0 * nu, nu, a, 0.0), 1.0)


def test_the_psd_split_adds_up_and_matches_the_sinc2_closed_form():
    s0, fmax, tau = 2e-12, 3000.0, 1e-3  # flat to 3 kHz: 6e-9 rad^2
    within, between = T.jitter_split([0.0, fmax], [s0, s0], tau)
    assert within + between == pytest.approx(s0 * fmax, rel=1e-12)
    assert T.psd_variance([0.0, fmax], [s0, s0]) == pytest.approx(s0 * fmax, rel=1e-12)
    assert between == pytest.approx(s0 / tau * _sinc2_integral(fmax * tau), rel=1e-5)
    # limits: an exposure much shorter than the jitter's period sees all of it move the frame; a long one, blur
    w_short, b_short = T.jitter_split([0.0, 10.0], [s0, s0], 1e-6)
    assert b_short == pytest.approx(10 * s0, rel=1e-6) and w_short < 1e-6 * b_short
    w_long, b_long = T.jitter_split([0.0, 1e5], [s0, s0], 1.0)
    assert w_long == pytest.approx(1e5 * s0, rel=1e-4)


def test_a_monte_carlo_record_has_the_psds_variance_and_split():
    # a two-node PSD (rising to 200 Hz, zero beyond), 10 ms exposures: records from los_series against the split
    f, s = [0.0, 200.0], [4e-12, 1e-12]
    tau = 10e-3
    within, between = T.jitter_split(f, s, tau)
    total = within + between
    t = np.arange(0, 20.0, tau / 40)  # 20 s at 4 kHz: 2000 exposures
    raw = np.concatenate([T.los_series(f, s, t, 0.0, seed=k) for k in range(4)])
    assert np.var(raw) == pytest.approx(total, rel=0.05)
    # the raw record averaged over each exposure: variance of the means = between, of the samples about them = within
    n = 40
    blocks = np.concatenate([T.los_series(f, s, t, 0.0, seed=10 + k)[: (t.size // n) * n].reshape(-1, n, 2)
                             for k in range(4)])
    assert np.var(blocks.mean(axis=1)) == pytest.approx(between, rel=0.05)
    assert np.mean(np.var(blocks, axis=1)) == pytest.approx(within, rel=0.05)
    # the synthesis of the exposure-averaged record directly (frame times 50 ms apart)
    frames = np.concatenate([T.los_series(f, s, np.arange(0, 20.0, 0.05), tau, seed=20 + k) for k in range(8)])
    assert np.var(frames) == pytest.approx(between, rel=0.1)


def test_the_within_exposure_jitter_blurs_as_a_gaussian_of_its_rms():
    f, s = [0.0, 2000.0], [1e-15, 1e-15]  # 1.4 urad rms, 0.5 of it within a 1 ms exposure
    tau = 1e-3
    m = Motion(jitter_psd_hz=f, jitter_psd_rad2_hz=s, source="flat")
    sig = np.sqrt(T.jitter_split(f, s, tau)[0]) * F
    nu = np.linspace(0, 4e4, 9)
    cam = CameraModel.for_image(uniform_image(300.0, 1.0, "mwir"), "insb", tau, motion=m)
    still = cam.with_motion(None)
    nu = nu[nu < 0.9 / (4e-6 * still.optics.f_number)]  # within the diffraction cutoff
    ratio = cam.mtf([4e-6], nu, 0 * nu)[0] / still.mtf([4e-6], nu, 0 * nu)[0]
    np.testing.assert_allclose(ratio, np.exp(-2 * np.pi**2 * sig**2 * nu**2), rtol=1e-12)
    res = run_camera(uniform_image(300.0, 1.0, "mwir"), "insb", tau, motion=m)
    assert res.header.jitter_within_rad == pytest.approx(sig / F, rel=1e-12)
    assert "jitter_psd=flat" in res.header.motion


def test_a_rolling_shutter_shifts_each_row_as_the_still_camera_sees_the_moved_scene():
    # a vertical line; rate x f x row time = 2 render pixels per FPA row, so row R (of 64, the middle 31.5) is
    # shifted by 2R - 63 render pixels: the independent computation is the still camera (the same smear, no row
    # time) on the line moved by that many pixels, row R of it
    n, tau, row_time = 128, 1e-5, 1e-4
    rate = 2 * 12.5e-6 / (F * row_time)

    def line(at):
        img = uniform_image(300.0, 1.0, "mwir", os_=2, n=n)
        img.radiance[:, 30:98, at] *= 50.0
        return img

    rolled = run_camera(line(64), "insb", tau, motion=Motion((rate, 0.0), row_time_s=row_time)).signal_e
    peak = float(np.ptp(rolled))
    for r in (20, 27, 31, 32, 40, 45):
        moved = run_camera(line(64 + 2 * r - 63), "insb", tau, motion=Motion((rate, 0.0))).signal_e
        assert np.abs(rolled[r] - moved[r]).max() < 1e-6 * peak, r
    # the lean in pixels per row: rate x f x row time / pitch (0.5 here), from the rows' centroids
    bg = float(np.median(rolled))
    x = np.arange(rolled.shape[1])
    c = [float(((rolled[r] - bg) * x).sum() / (rolled[r] - bg).sum()) for r in (24, 40)]
    assert (c[1] - c[0]) / 16 == pytest.approx(rate * F * row_time / 25e-6, rel=0.02)
    # a rate down the columns (the rows' positions shifted: the DFT at shifted positions), the same check on a
    # bright square moved down by 2R - 63 render pixels
    def square(down):
        img = uniform_image(300.0, 1.0, "mwir", os_=2, n=n)
        img.radiance[:, 54 + down:74 + down, 50:70] *= 50.0
        return img

    rolled_y = run_camera(square(0), "insb", tau, motion=Motion((0.0, rate), row_time_s=row_time)).signal_e
    for r in (28, 31, 32, 35):
        moved = run_camera(square(2 * r - 63), "insb", tau, motion=Motion((0.0, rate))).signal_e
        assert np.abs(rolled_y[r] - moved[r]).max() < 1e-6 * float(np.ptp(rolled_y)), r
    # a line of sight at rest: the rolling rows' evaluation equals the still frame (the fold), to rounding
    still = run_camera(line(64), "insb", tau).signal_e
    tiny = run_camera(line(64), "insb", tau, motion=Motion((1e-15, 0.0), row_time_s=row_time)).signal_e
    np.testing.assert_allclose(tiny, still, rtol=1e-9)


def test_a_still_motion_is_the_still_camera_and_bad_motion_is_refused():
    img = uniform_image(300.0, 1.0, "mwir")
    a = run_camera(img, "insb", 1e-3, seed=1)
    b = run_camera(img, "insb", 1e-3, seed=1, motion=Motion())
    np.testing.assert_array_equal(a.frame, b.frame)
    assert b.header.motion is None
    for bad, match in [(dict(los_rate_rad_s=(np.nan, 0.0)), "finite"),
                       (dict(row_time_s=-1.0), "row time"),
                       (dict(jitter_psd_hz=(0.0, 1.0)), "both"),
                       (dict(jitter_psd_hz=(1.0, 1.0), jitter_psd_rad2_hz=(1.0, 1.0)), "increasing"),
                       (dict(jitter_psd_hz=(0.0, 1.0), jitter_psd_rad2_hz=(1.0, -1.0)), ">= 0")]:
        with pytest.raises(ValueError, match=match):
            Motion(**bad)
    with pytest.raises(ValueError, match="differentiable"):
        CameraOptions(fast=False, motion=Motion((1e-3, 0.0)))
    with pytest.raises(ValueError, match="full_frame"):
        CameraOptions(full_frame=True, motion=Motion((1e-3, 0.0), row_time_s=1e-5))
    assert dataclasses.replace(Motion(), row_time_s=1e-5).rolling is False  # no rate: nothing to shift
