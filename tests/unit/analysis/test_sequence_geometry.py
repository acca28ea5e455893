"""A moving sequence's geometry (mitsuba_ir.analysis.sequence_geometry): the frames' engagement from the spec's
trajectory, the geometry blocks' tolerance, the spec's checks of a trajectory."""
from __future__ import annotations

import numpy as np
import pytest

from mitsuba_ir.analysis import sequence as Q
from mitsuba_ir.analysis.sequence_geometry import (
    block_scenario,
    engagement_geometry,
    frame_coordinates,
    geometry_blocks,
    image_length_px,
)
from mitsuba_ir.config.scenario import DEFAULT

SMALL = dict(frames=40, dwell_s=4.0, dt_s=0.1, spacing_m=0.02, length_m=0.6, estimate_every=0, check_frames=[])


def test_the_image_length_is_the_target_over_the_ifov_and_range():
    """L / (IFOV R): the 11.5 m missile at the thesis' 15794 m through 25 um pixels at f = 6 m is 174.8 pixels."""
    assert image_length_px(15794.0, DEFAULT) == pytest.approx(11.5 * 6.0 / (25e-6 * 15794.0), rel=1e-12)
    assert image_length_px(2 * 15794.0, DEFAULT) == pytest.approx(0.5 * image_length_px(15794.0, DEFAULT))


def test_every_frame_lies_within_the_tolerance_of_its_blocks_reference():
    """A receding and climbing target (range 15 -> 18 km, altitude 13.2 -> 15.84 km: the elevation constant): every
    frame's image length within the tolerance of its block's reference, the references among the frames, the given
    references kept, the blocks covering a 29 px change in about 29 / (2 x 0.25) blocks."""
    spec = Q.load_spec({**SMALL, "frames": 400, "geometry_tolerance_px": 10.0, "trajectory": {"range_m": [15e3, 18e3],
                                                                "target_altitude_m": [13.2e3, 15.84e3]}})
    g = engagement_geometry(spec, DEFAULT)
    assert np.ptp(g.elevation_deg) < 1e-6 and np.allclose(g.aspect_deg, g.elevation_deg, atol=1e-9)
    L = image_length_px(g.range_m, DEFAULT)
    for tol in (0.25, 1.0):
        b = geometry_blocks(g, DEFAULT, tol, 0.25, references=[7, 399])
        assert {7, 399} <= set(b.reference.tolist())
        assert np.all(np.abs(L - L[b.reference[b.block]]) <= tol + 1e-12)
        assert np.all(b.reference[b.block[b.reference]] == b.reference)  # a reference is in its own block
        span = np.ptp(L)  # 0.074 px per frame
        assert span / (2 * tol) - 1 <= len(b) <= span / tol + 3, (len(b), span)
    still = geometry_blocks(engagement_geometry(Q.load_spec({**SMALL, "trajectory": {"range_m": 15794.0}}), DEFAULT),
                            DEFAULT)
    assert len(still) == 1 and np.all(still.block == 0)


def test_a_blocks_scenario_is_its_reference_frames_engagement():
    spec = Q.load_spec({**SMALL, "trajectory": {"range_m": [15e3, 18e3], "target_altitude_m": [13.2e3, 15.84e3]}})
    g = engagement_geometry(spec, DEFAULT)
    s = block_scenario(g, 10, DEFAULT)
    assert s.target_distance_m == pytest.approx(g.range_m[10]) and s.slant_range_m == pytest.approx(g.range_m[10])
    assert s.elevation_deg == pytest.approx(g.elevation_deg[10], abs=1e-9)
    c = frame_coordinates(g, DEFAULT, len(g))
    assert np.array_equal(c["range_m"], g.range_m) and c["aspect_deg"].shape == (40,)
    still = frame_coordinates(None, DEFAULT, 3)
    want = {"range_m": DEFAULT.target_distance_m, "elevation_deg": DEFAULT.elevation_deg,
            "aspect_deg": DEFAULT.elevation_deg, "los_azimuth_deg": DEFAULT.los_azimuth_deg,
            "target_altitude_m": DEFAULT.target_altitude_m, "observer_altitude_m": DEFAULT.observer_altitude_m}
    assert set(still) == set(want) == set(c)
    for k, v in want.items():
        assert still[k].shape == (3,) and np.all(still[k] == pytest.approx(v)), k


def test_a_non_default_scenario_and_engagement_carry_into_the_blocks():
    """The linear form's defaults are the given scenario's (an observer at 2 km); a block's scenario carries the
    frame's line-of-sight azimuth and observer altitude."""
    import dataclasses

    sc = dataclasses.replace(DEFAULT, observer_altitude_m=2000.0, los_azimuth_deg=70.0)
    spec = Q.load_spec({**SMALL, "trajectory": {"range_m": [15e3, 18e3], "target_altitude_m": [13.2e3, 15.84e3]}})
    g = engagement_geometry(spec, sc)
    assert np.all(g.observer_altitude_m == 2000.0) and np.allclose(g.los_azimuth_deg, 70.0)
    s = block_scenario(g, 5, DEFAULT)  # the frame's engagement, whatever the scenario it is put on
    assert s.observer_altitude_m == 2000.0 and s.los_azimuth_deg == pytest.approx(70.0)
    assert s.elevation_deg == pytest.approx(g.elevation_deg[5], abs=1e-9)


def test_a_frame_joins_the_nearest_reference_in_time_and_the_tolerance_is_inclusive():
    spec = Q.load_spec({**SMALL, "frames": 400, "geometry_tolerance_px": 10.0, "trajectory": {"range_m": [15e3, 18e3],
                                                                "target_altitude_m": [13.2e3, 15.84e3]}})
    g = engagement_geometry(spec, DEFAULT)
    b = geometry_blocks(g, DEFAULT, 100.0, 1.0, references=[0, 399])  # every frame near both references
    assert list(b.reference) == [0, 399]
    assert np.all(b.block[:199] == 0) and np.all(b.block[201:] == 1) and b.block[200] == 1
    L = image_length_px(g.range_m, DEFAULT)
    exact = float(abs(L[10] - L[0]))  # the tolerance at most: a frame exactly at it is no new reference
    assert 10 not in geometry_blocks(g, DEFAULT, exact, 1.0, references=[0]).reference
    assert 10 in geometry_blocks(g, DEFAULT, 0.999 * exact, 1.0, references=[0]).reference
    climb = Q.load_spec({**SMALL, "trajectory": {"range_m": 20e3, "target_altitude_m": [12e3, 13e3]}})
    gc = engagement_geometry(climb, DEFAULT)
    d = float(abs(gc.elevation_deg[10] - gc.elevation_deg[0]))
    assert 10 not in geometry_blocks(gc, DEFAULT, 100.0, d, references=[0]).reference
    assert 10 in geometry_blocks(gc, DEFAULT, 100.0, 0.999 * d, references=[0]).reference


@pytest.mark.parametrize("traj, start, needle", [
    ({"range_m": [15e3, 18e3], "aspect_deg": 10.0}, "trajectory: the scene's", "missile stands vertical"),
    ({"aspect_deg": [61.6, 80.0]}, "trajectory: the scene's",
     "at t = 4 s the trajectory's aspect is 80.000 deg"),  # the worst frame named
    ({"range_m": [15e3, 18e3], "speed": 3}, "trajectory: unknown key", "'speed'"),
    ({"range_m": [15e3, float("nan")]}, "trajectory range_m: not finite", "nan"),
    ({"file": "/nonexistent/track.csv"}, "trajectory file /nonexistent/track.csv", "does not exist"),
])
def test_a_trajectory_that_cannot_run_is_one_line_naming_it(traj, start, needle):
    with pytest.raises(ValueError) as e:
        Q.load_spec({**SMALL, "trajectory": traj})
    msg = str(e.value)
    assert msg.startswith("sequence spec: " + start) and needle in msg and "\n" not in msg, msg


def test_the_spec_refuses_a_bad_atmosphere_source_and_tolerance():
    with pytest.raises(ValueError, match="atmosphere"):
        Q.load_spec({**SMALL, "atmosphere": "modtran"})
    with pytest.raises(ValueError, match="geometry_tolerance_px"):
        Q.load_spec({**SMALL, "geometry_tolerance_px": 0})


def test_estimates_of_several_blocks_merge_in_frame_order():
    """Columns interleaved by frame; a value of the run the blocks share stays one value, one they do not (the
    texels' size at each block's range) becomes a column, each frame its block's; CPU times add."""
    from mitsuba_ir.analysis.sequence_estimates import FrameEstimates

    a = FrameEstimates([1, 5], [0.2, 1.0], {"inverse": 2.0}, None,
                       {"peak_temperature_k": [500.0, 600.0], "texel_m": 0.06, "method": "texels"})
    b = FrameEstimates([3], [0.6], {"inverse": 1.0}, None,
                       {"peak_temperature_k": [550.0], "texel_m": 0.07, "method": "texels"})
    m = Q.merge_estimates([a, b])
    assert m.frames == [1, 3, 5] and m.time_s == [0.2, 0.6, 1.0] and m.cpu_s == {"inverse": 3.0}
    assert m.inverse["peak_temperature_k"] == [500.0, 550.0, 600.0]
    assert m.inverse["texel_m"] == [0.06, 0.07, 0.06] and m.inverse["method"] == "texels"
    assert m.parametric is None


def test_the_aspect_tolerance_is_inclusive():
    """A tilted missile (aspect 61.6 -> 62 deg while the elevation stays): refused beyond the tolerance, accepted at
    exactly its largest difference."""
    traj = {"aspect_deg": [61.6, 62.0]}
    g = engagement_geometry(Q.load_spec({**SMALL, "trajectory": traj, "geometry_tolerance_deg": 5.0}), DEFAULT)
    worst = float(np.max(np.abs(g.aspect_deg - g.elevation_deg)))
    assert Q.load_spec({**SMALL, "trajectory": traj, "geometry_tolerance_deg": worst}).trajectory == traj
    with pytest.raises(ValueError, match="missile stands vertical"):
        Q.load_spec({**SMALL, "trajectory": traj, "geometry_tolerance_deg": 0.999 * worst})


def test_the_laser_follows_the_trajectorys_elevation():
    """Still: the scenario's elevation (None); a trajectory at one elevation other than the scenario's: that
    elevation, and the heating run is the one of a scenario at it; a climbing one: the elevation at 129 times over
    the dwell, the heating differing from a fixed beam's."""
    import dataclasses
    import math

    from mitsuba_ir.analysis.heat import run_heat

    assert Q.beam_elevation(Q.load_spec(SMALL), DEFAULT) is None
    flat = Q.load_spec({**SMALL, "power_w": 15e3, "trajectory": {"range_m": 20e3}})  # the scenario altitude: 44 deg
    el = Q.beam_elevation(flat, DEFAULT)
    assert el == pytest.approx(math.degrees(math.asin(DEFAULT.target_altitude_m / 20e3)), abs=1e-9)
    at = dataclasses.replace(DEFAULT, target_distance_m=20e3).with_consistent_geometry({"target_distance_m"})
    a, _ = Q.heat_frames(flat, DEFAULT)
    b, _ = Q.heat_frames(Q.load_spec({**SMALL, "power_w": 15e3}), at)
    np.testing.assert_allclose(a.T, b.T, rtol=0, atol=1e-9)
    climb = Q.load_spec({**SMALL, "power_w": 15e3, "trajectory": {"range_m": 20e3, "target_altitude_m": [10e3, 16e3]}})
    ts, els = Q.beam_elevation(climb, DEFAULT)
    assert len(ts) == Q.BEAM_SAMPLES and ts[0] == 0.0 and ts[-1] == SMALL["dwell_s"] and els[-1] > els[0] + 15
    swept, _ = Q.heat_frames(climb, DEFAULT)
    hs = dataclasses.replace(climb.heat_spec(), dt_s=swept.times_s[1] - swept.times_s[0])
    fixed = run_heat(hs, DEFAULT, save_every=1, elevation=els[0])
    assert swept.peak_temperature_k[-1] != pytest.approx(fixed.peak_temperature_k[-1], rel=1e-3)


def test_an_engagement_that_needs_too_many_blocks_is_refused_before_any_work():
    """40 -> 15 km over 100 frames changes the image by 115 px: a block per frame at 0.25 px, beyond the limit
    (each block holds a render per band); a 5 px tolerance takes it in fewer blocks."""
    from mitsuba_ir.analysis.sequence_geometry import MAX_GEOMETRY_BLOCKS

    closing = {**SMALL, "frames": 100, "trajectory": {"range_m": [40e3, 15e3], "target_altitude_m": [35e3, 13.2e3]}}
    with pytest.raises(ValueError) as e:
        Q.load_spec(closing)
    assert f"at most {MAX_GEOMETRY_BLOCKS}" in str(e.value) and "100 geometry blocks" in str(e.value), str(e.value)
    ok = Q.load_spec({**closing, "geometry_tolerance_px": 5.0})
    n = len(geometry_blocks(engagement_geometry(ok, DEFAULT), DEFAULT, 5.0, 0.25))
    assert 10 <= n <= MAX_GEOMETRY_BLOCKS


def test_a_trajectory_file_is_read_relative_to_the_specs_folder(tmp_path):
    """A spec file with ``trajectory: {file: track.csv}`` beside it: the frames' engagement is the CSV's (a target
    at 13.9 km receding from 15 to 16 km of ground range over the dwell, the missile vertical)."""
    import math

    from mitsuba_ir.physics.trajectory import CSV_COLUMNS

    rows = [",".join(CSV_COLUMNS)]
    for t, ground in ((0.0, 15e3), (4.0, 16e3)):
        rows.append(f"{t},0,0,0,0,{ground},13900,0,90")
    (tmp_path / "track.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "spec.yaml").write_text("frames: 40\ndwell_s: 4.0\ndt_s: 0.1\nspacing_m: 0.02\nlength_m: 0.6\n"
                                        "estimate_every: 0\ncheck_frames: []\ngeometry_tolerance_px: 10\n"
                                        "trajectory:\n  file: track.csv\n")
    spec = Q.load_spec(tmp_path / "spec.yaml")
    assert spec.trajectory["file"] == str(tmp_path / "track.csv")
    g = engagement_geometry(spec, DEFAULT)
    t = spec.frame_times()
    np.testing.assert_allclose(g.range_m, np.hypot(15e3 + 250.0 * t, 13900.0), rtol=1e-12)
    np.testing.assert_allclose(g.aspect_deg, g.elevation_deg, atol=1e-9)
    assert g.elevation_deg[0] == pytest.approx(math.degrees(math.atan2(13900.0, 15e3 + 25.0)), abs=1e-9)


def test_the_line_of_sights_rate_on_the_focal_plane():
    """Its magnitude is the engagement's line-of-sight rate (|d u / dt|, computed apart in the trajectory's
    geometry); a target climbing in the line of sight's vertical plane moves along the columns (y) only, one
    crossing the line of sight horizontally mostly along the rows (x); a step-staring camera's smear is rate x tau /
    IFOV; still: zeros."""
    from mitsuba_ir.analysis.sequence_geometry import los_rate_fpa, smear_px
    from mitsuba_ir.physics.trajectory import CSV_COLUMNS

    climb = Q.load_spec({**SMALL, "geometry_tolerance_px": 10.0,
                         "trajectory": {"range_m": [15e3, 16e3], "target_altitude_m": [13.0e3, 14.5e3]}})
    g = engagement_geometry(climb, DEFAULT)
    r = los_rate_fpa(climb, DEFAULT)
    np.testing.assert_allclose(np.hypot(r[:, 0], r[:, 1]), g.los_rate_rad_s, rtol=1e-9)
    assert np.max(np.abs(r[:, 0])) < 1e-12 * np.max(np.abs(r[:, 1])) and np.all(np.abs(r[:, 1]) > 0)
    assert np.all(r[:, 1] < 0)  # the line of sight rises: the image moves up the columns (y runs down them)
    np.testing.assert_allclose(smear_px(r, 1e-3, DEFAULT), g.los_rate_rad_s * 1e-3 / DEFAULT.ifov_rad, rtol=1e-12)
    still = los_rate_fpa(Q.load_spec(SMALL), DEFAULT)
    assert still.shape == (40, 2) and np.all(still == 0)
    high = Q.load_spec({**SMALL, "geometry_tolerance_px": 10.0, "trajectory": {
        "range_m": [15e3, 16e3], "target_altitude_m": [13.0e3, 14.5e3], "observer_altitude_m": 2000.0}})
    np.testing.assert_allclose(np.hypot(*los_rate_fpa(high, DEFAULT).T), engagement_geometry(high, DEFAULT)
                               .los_rate_rad_s, rtol=1e-9)  # an observer off the origin
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        rows = [",".join(CSV_COLUMNS)] + [f"{t},0,0,0,{200.0 * t},15000,13900,0,90" for t in (0.0, 4.0)]
        (Path(d) / "cross.csv").write_text("\n".join(rows) + "\n")
        # the observer flying west at 50 m/s while the target flies east at 200: their relative motion counts
        fly = [",".join(CSV_COLUMNS)] + [f"{t},{-50.0 * t},0,0,{200.0 * t},15000,13900,0,90" for t in (0.0, 4.0)]
        (Path(d) / "fly.csv").write_text("\n".join(fly) + "\n")
        cross = Q.load_spec({**SMALL, "geometry_tolerance_px": 10.0, "trajectory": {"file": str(Path(d) / "cross.csv")}})
        both = Q.load_spec({**SMALL, "geometry_tolerance_px": 10.0, "trajectory": {"file": str(Path(d) / "fly.csv")}})
        rc, rb = los_rate_fpa(cross, DEFAULT), los_rate_fpa(both, DEFAULT)
        gc, gb = engagement_geometry(cross, DEFAULT), engagement_geometry(both, DEFAULT)
    np.testing.assert_allclose(np.hypot(rc[:, 0], rc[:, 1]), gc.los_rate_rad_s, rtol=1e-9)
    np.testing.assert_allclose(np.hypot(rb[:, 0], rb[:, 1]), gb.los_rate_rad_s, rtol=1e-9)
    assert rb[0, 0] == pytest.approx(250.0 / gb.range_m[0], rel=1e-4)  # 0.1 s in, the line of sight ~north
    # mostly along the rows, eastward = +x (the line of sight x the vertical); the elevation falls a little as the
    # target moves off: |y| ~ 4 % of |x|
    assert np.all(rc[:, 0] > 0) and np.all(np.abs(rc[:, 1]) < 0.1 * np.abs(rc[:, 0]))


def test_each_blocks_motion_is_its_reference_frames_rate_when_step_staring():
    """step_stare: one Motion per block, the reference frame's line-of-sight rate (with the spec's jitter PSD kept);
    tracking or still: the spec's own motion (None without a PSD) for every block; the blocks split by the smear."""
    from mitsuba_ir.analysis.sequence_geometry import los_rate_fpa

    traj = {"range_m": [15e3, 16e3], "target_altitude_m": [13.0e3, 14.5e3]}
    stare = Q.load_spec({**SMALL, "geometry_tolerance_px": 1.0, "camera_pointing": "step_stare", "trajectory": traj})
    geom, blocks = Q.sequence_blocks(stare, DEFAULT)
    motions = Q.block_motions(stare, DEFAULT, blocks)
    rate = los_rate_fpa(stare, DEFAULT)
    assert len(motions) == len(blocks)
    for m, r in zip(motions, blocks.reference):
        assert m.los_rate_rad_s == pytest.approx(tuple(rate[r]), rel=1e-15) and m.jitter_psd_hz is None
    track = Q.load_spec({**SMALL, "geometry_tolerance_px": 1.0, "trajectory": traj})
    _, tb = Q.sequence_blocks(track, DEFAULT)
    assert Q.block_motions(track, DEFAULT, tb) == [None] * len(tb)
    assert Q.block_motions(Q.load_spec(SMALL), DEFAULT, None) == [None]
    assert Q.sequence_blocks(Q.load_spec(SMALL), DEFAULT) == (None, None)
    # at a fixed range climbing 1 km/s (the elevation's tolerance opened): the image keeps its length, one block for a
    # tracking camera; the step-staring camera's smear grows from 13.9 to 16.8 px: 3 blocks at a 1 px tolerance
    climb = {"range_m": 20e3, "target_altitude_m": [10e3, 14e3]}
    kw = {**SMALL, "trajectory": climb, "geometry_tolerance_px": 1.0, "geometry_tolerance_deg": 90.0}
    assert len(Q.sequence_blocks(Q.load_spec(kw), DEFAULT)[1]) == 1
    assert len(Q.sequence_blocks(Q.load_spec({**kw, "camera_pointing": "step_stare"}), DEFAULT)[1]) == 3
    from mitsuba_ir.analysis.sequence_geometry import smear_px

    s = Q.load_spec({**kw, "camera_pointing": "step_stare"})
    sm = smear_px(los_rate_fpa(s, DEFAULT), s.integration_time_s, DEFAULT)
    g = engagement_geometry(s, DEFAULT)
    exact = float(abs(sm[10] - sm[0]))  # the smear's tolerance is inclusive too
    assert 10 not in geometry_blocks(g, DEFAULT, exact, 90.0, [0], sm).reference
    assert 10 in geometry_blocks(g, DEFAULT, 0.999 * exact, 90.0, [0], sm).reference


def _boresight_offset(spec, lag_s):
    """The target's angle from a boresight pointed at where the target was ``lag_s`` before each frame, from the
    trajectory's positions alone (no rate): the unit vectors' difference on the image's axes (x = the line of sight
    x the vertical, y down a column)."""
    from mitsuba_ir.analysis.sequence_geometry import spec_trajectory

    tr = spec_trajectory(spec, DEFAULT)
    t = spec.frame_times()

    def unit(tt):
        obs, tgt = tr.at(tt)[:2]
        d = tgt - obs
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    u, u0 = unit(t), unit(t - lag_s)
    right = np.cross(u, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right, axis=1, keepdims=True)
    up = np.cross(right, u)
    du = u - u0
    return np.column_stack([np.sum(du * right, axis=1), -np.sum(du * up, axis=1)])


def test_a_lagging_tracker_leaves_the_target_ahead_of_its_boresight_by_the_angle_it_moved():
    """tracking_offsets against the angle the line of sight turned over the lag (from positions, not rates), for a
    climbing and a crossing target, plus the constant bias on both axes; without a trajectory only the bias."""
    from mitsuba_ir.analysis.sequence_geometry import tracking_offsets
    from mitsuba_ir.physics.trajectory import CSV_COLUMNS

    lag = 4e-3
    climb = Q.load_spec({**SMALL, "dwell_s": 5.0, "geometry_tolerance_px": 10.0, "tracking_lag_s": lag,
                         "tracking_bias_urad": [3.0, -2.0],
                         "trajectory": {"range_m": [15e3, 16e3], "target_altitude_m": [13.0e3, 14.5e3]}})
    want = _boresight_offset(climb, lag) + np.array([3e-6, -2e-6])
    got = tracking_offsets(climb, DEFAULT)
    assert got.shape == (40, 2)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-3 * np.max(np.abs(want - [3e-6, -2e-6])))
    assert np.all(got[:, 1] - (-2e-6) < 0)  # the target rises ahead of the boresight: up the columns
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        rows = [",".join(CSV_COLUMNS)] + [f"{t},0,0,0,{200.0 * t},15000,13900,0,90" for t in (-1.0, 5.0)]
        (Path(d) / "cross.csv").write_text("\n".join(rows) + "\n")
        cross = Q.load_spec({**SMALL, "geometry_tolerance_px": 10.0, "tracking_lag_s": lag,
                             "trajectory": {"file": str(Path(d) / "cross.csv")}})
        want = _boresight_offset(cross, lag)
        got = tracking_offsets(cross, DEFAULT)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-3 * np.max(np.abs(want)))
    assert np.all(got[:, 0] > 0)  # eastward, ahead along the rows
    still = Q.load_spec({**SMALL, "tracking_lag_s": lag, "tracking_bias_urad": [1.5, 0.0]})
    np.testing.assert_array_equal(tracking_offsets(still, DEFAULT), np.tile([1.5e-6, 0.0], (40, 1)))
    assert not Q.load_spec({**SMALL, "tracking_lag_s": lag}).los_moves()  # no trajectory: a lag moves nothing
    assert still.los_moves() and climb.los_moves() and not Q.load_spec(SMALL).los_moves()


@pytest.mark.parametrize("bad, needle", [
    ({"tracking_lag_s": -1e-3}, "tracking_lag_s: Input should be greater than or equal to 0"),
    ({"tracking_lag_s": float("inf")}, "tracking_lag_s: Input should be a finite number"),
    ({"tracking_bias_urad": [1.0]}, "tracking_bias_urad"),
    ({"tracking_bias_urad": [1.0, float("nan")]}, "tracking_bias_urad must be two finite angles [x, y] in urad"),
    ({"tracking_bias_urad": [1.0, 2.0, 3.0]}, "tracking_bias_urad"),
])
def test_a_bad_tracker_error_is_one_line_naming_its_key(bad, needle):
    with pytest.raises(ValueError) as e:
        Q.load_spec({**SMALL, **bad})
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_the_frames_offsets_are_the_jitter_plus_the_trackers_error_in_render_pixels():
    """los_shifts: the tracker's angle x range / the object-plane pixel added to the same seeded jitter draws."""
    from types import SimpleNamespace

    from mitsuba_ir.analysis.sequence_geometry import tracking_offsets

    img = SimpleNamespace(header=SimpleNamespace(range_m=15794.0, object_plane_pixel_m=0.033))
    base = {**SMALL, "los_jitter_urad": 4.0, "geometry_tolerance_px": 10.0,
            "trajectory": {"range_m": [15e3, 16e3], "target_altitude_m": [13.0e3, 14.5e3]}}
    plain = Q.los_shifts(Q.load_spec(base), DEFAULT, img)
    spec = Q.load_spec({**base, "tracking_lag_s": 3e-3, "tracking_bias_urad": [2.0, 1.0]})
    ang = tracking_offsets(spec, DEFAULT)
    np.testing.assert_allclose(Q.los_shifts(spec, DEFAULT, img) - plain, ang[:, ::-1] * 15794.0 / 0.033, rtol=1e-12)
    alone = Q.los_shifts(Q.load_spec({**SMALL, "tracking_bias_urad": [2.0, 1.0]}), DEFAULT, img)
    np.testing.assert_allclose(alone, np.tile([1e-6, 2e-6], (40, 1)) * 15794.0 / 0.033, rtol=1e-12)
