"""Trajectories and the engagement's geometry per frame (mitsuba_ir.physics.trajectory, io.trajectory): closed forms
of the linear motion, a crossing target's rates, the aspect's definition, the still engagement against the
scenario, the sun's relative azimuth, and every refusal naming what is wrong."""
import math

import numpy as np
import pytest

from mitsuba_ir.config.scenario import DEFAULT
from mitsuba_ir.io.trajectory import load_trajectory, read_trajectory_csv, trajectory_from_spec
from mitsuba_ir.physics.sun import SunPosition
from mitsuba_ir.physics.trajectory import CSV_COLUMNS, LINEAR_RANGE_ERROR, Trajectory, TrajectoryError


def test_the_linear_motion_is_linear_in_time_and_its_elevation_the_right_triangles():
    """Range, aspect and target altitude linear from start to end (the range within LINEAR_RANGE_ERROR of the
    line, the aspect within 1e-4 deg: the samples' interpolation); the elevation asin(dh / R), the ground range
    sqrt(R^2 - dh^2), the azimuth the one asked; receding along a fixed line of sight, the range rate (R1 - R0) / T
    and no line-of-sight rate."""
    tr = Trajectory.linear(30.0, range_m=(40e3, 15e3), aspect_deg=(20.0, 70.0), target_altitude_m=(3e3, 6e3),
                           observer_altitude_m=500.0, los_azimuth_deg=123.0)
    t = np.linspace(0.0, 30.0, 97)
    g = tr.geometry(t)
    f = t / 30.0
    r, h = 40e3 - 25e3 * f, 3e3 + 3e3 * f
    assert np.max(np.abs(g.range_m / r - 1)) < LINEAR_RANGE_ERROR
    assert np.max(np.abs(g.aspect_deg - (20.0 + 50.0 * f))) < 1e-4
    np.testing.assert_allclose(g.target_altitude_m, h, rtol=1e-12)
    np.testing.assert_allclose(g.observer_altitude_m, 500.0)
    np.testing.assert_allclose(np.sin(np.radians(g.elevation_deg)), (h - 500.0) / g.range_m, rtol=1e-12)
    np.testing.assert_allclose(g.ground_range_m, np.sqrt(g.range_m ** 2 - (h - 500.0) ** 2), rtol=1e-9)
    np.testing.assert_allclose(g.los_azimuth_deg, 123.0, atol=1e-9)
    # receding along a fixed line of sight (altitude in proportion to the range): no line-of-sight rate
    flat = Trajectory.linear(10.0, range_m=(20e3, 30e3), target_altitude_m=(5e3, 7.5e3),
                             aspect_deg=30.0).geometry([2.0, 7.0])
    np.testing.assert_allclose(flat.elevation_deg, math.degrees(math.asin(0.25)), atol=1e-9)
    np.testing.assert_allclose(flat.range_rate_m_s, 1e3, rtol=1e-5)  # the samples' chords: 7e-6
    np.testing.assert_allclose(flat.los_rate_rad_s, 0.0, atol=1e-9)


def test_a_still_trajectory_is_the_scenarios_engagement():
    """No motion: one sample, every frame the scenario's geometry (slant range, elevation), the missile vertical
    (aspect = elevation), the rates zero; the spec's defaults are the scenario's."""
    sc = DEFAULT
    tr = trajectory_from_spec({"duration_s": 5.0}, sc)
    g = tr.geometry(np.linspace(0.0, 5.0, 4))
    np.testing.assert_allclose(g.range_m, sc.slant_range_m, rtol=1e-12)
    np.testing.assert_allclose(g.elevation_deg, sc.elevation_deg, atol=1e-9)
    np.testing.assert_allclose(g.aspect_deg, sc.elevation_deg, atol=1e-9)
    np.testing.assert_allclose(tr.axis, [[0.0, 0.0, 1.0]], atol=1e-12)
    np.testing.assert_allclose(g.los_azimuth_deg, sc.los_azimuth_deg, atol=1e-9)
    assert np.all(g.los_rate_rad_s == 0) and np.all(g.range_rate_m_s == 0) and len(tr.time_s) == 1


def test_a_crossing_target_has_the_closed_form_rates():
    """A target flying at v across the line of sight, closest at t = 0 at range R0 (samples, straight and level):
    the line-of-sight rate at closest approach v / R0, the range sqrt(R0^2 + v^2 t^2), the range rate
    v^2 t / R(t), the line-of-sight rate v R0 / R^2 at any t."""
    v, y0, dh = 300.0, 8e3, 6e3
    r0 = math.hypot(y0, dh)
    t = np.linspace(-20.0, 20.0, 41)
    cols = {"time_s": t, "observer_east_m": 0 * t, "observer_north_m": 0 * t, "observer_up_m": 0 * t,
            "target_east_m": v * t, "target_north_m": 0 * t + y0, "target_up_m": 0 * t + dh,
            "target_heading_deg": 0 * t + 90.0, "target_pitch_deg": 0 * t}
    g = Trajectory.from_samples(cols).geometry([-12.5, 0.0, 7.25, 20.0])
    tt = np.array([-12.5, 0.0, 7.25, 20.0])
    rr = np.sqrt(r0 ** 2 + (v * tt) ** 2)
    np.testing.assert_allclose(g.range_m, rr, rtol=1e-12)
    np.testing.assert_allclose(g.range_rate_m_s, v ** 2 * tt / rr, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(g.los_rate_rad_s, v * r0 / rr ** 2, rtol=1e-9)
    assert g.los_rate_rad_s[1] == pytest.approx(v / r0, rel=1e-12)
    # the axis along the flight (east), the line of sight at closest approach due north and up: broadside
    assert g.aspect_deg[1] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(np.sin(np.radians(g.aspect_deg)), np.abs(v * tt) / rr, rtol=1e-9, atol=1e-12)


def test_aspect_is_the_angle_from_broadside_and_a_vertical_missile_shows_its_elevation():
    """aspect = asin |axis . u|: a vertical missile at elevation e shows aspect e; tilted towards the observer by
    aspect - e in the line of sight's vertical plane (the linear form's axis) at any asked aspect; nose-on 90."""
    for el_target in (5e3, 13.9e3):
        tr = Trajectory.linear(0.0, range_m=20e3, aspect_deg=0.0, target_altitude_m=el_target)
        g0 = tr.geometry([0.0])
        e = math.degrees(math.asin(el_target / 20e3))
        for asp in (0.0, 12.5, e, 77.0, 90.0):
            g = Trajectory.linear(0.0, range_m=20e3, aspect_deg=asp, target_altitude_m=el_target).geometry([0.0])
            assert g.aspect_deg[0] == pytest.approx(asp, abs=1e-6)
        vertical = Trajectory.linear(0.0, range_m=20e3, aspect_deg=e, target_altitude_m=el_target)
        np.testing.assert_allclose(vertical.axis[0], [0.0, 0.0, 1.0], atol=1e-12)
        assert g0.elevation_deg[0] == pytest.approx(e, abs=1e-9)


def test_the_suns_azimuth_is_given_against_the_line_of_sight():
    """sun_relative_azimuth = sun azimuth - line-of-sight azimuth, in (-180, 180]; the zenith the sun's."""
    for los, sun_az, want in ((40.0, 100.0, 60.0), (350.0, 10.0, 20.0), (10.0, 350.0, -20.0), (0.0, 180.0, 180.0),
                              (90.0, 270.0, 180.0), (200.0, 10.0, 170.0)):
        tr = Trajectory.linear(0.0, range_m=20e3, aspect_deg=30.0, target_altitude_m=5e3, los_azimuth_deg=los)
        g = tr.geometry([0.0], SunPosition(30.0, sun_az, 100))
        assert g.sun_relative_azimuth_deg[0] == pytest.approx(want, abs=1e-9), (los, sun_az)
        assert g.sun_zenith_deg[0] == 30.0 and g.los_azimuth_deg[0] == pytest.approx(los % 360.0, abs=1e-9)
    assert Trajectory.linear(0.0, range_m=2e4, aspect_deg=3.0, target_altitude_m=5e3).geometry([0.0]).sun_zenith_deg \
        is None


def test_a_sampled_trajectory_is_interpolated_linearly_and_refuses_times_outside_it():
    t = np.array([0.0, 1.0, 3.0])
    cols = {c: np.zeros(3) for c in CSV_COLUMNS}
    cols.update(time_s=t, target_north_m=np.array([1e3, 2e3, 6e3]), target_up_m=np.array([1e3, 1e3, 3e3]),
                target_pitch_deg=np.full(3, 90.0))
    tr = Trajectory.from_samples(cols)
    obs, tgt, ax, vo, vt = tr.at([0.5, 2.0])
    np.testing.assert_allclose(tgt, [[0.0, 1.5e3, 1e3], [0.0, 4e3, 2e3]])
    np.testing.assert_allclose(vt, [[0.0, 1e3, 0.0], [0.0, 2e3, 1e3]])
    np.testing.assert_allclose(ax, [[0.0, 0.0, 1.0]] * 2, atol=1e-12)
    for bad in (-0.1, 3.1):
        with pytest.raises(TrajectoryError, match="outside"):
            tr.geometry([bad])


@pytest.mark.parametrize("kw, match", [
    (dict(time_s=[0.0, 0.0]), "strictly increasing"),
    (dict(target_up_m=[-1.0, 5.0]), "above the observer"),
    (dict(target_east_m=[float("nan"), 1.0]), "non-finite"),
    (dict(target_pitch_deg=[91.0, 0.0]), "pitch"),
    (dict(target_east_m=[0.0, 1e3], target_north_m=[0.0, 1e3]), "straight above"),
])
def test_a_bad_sampled_trajectory_is_named(kw, match):
    cols = {"time_s": [0.0, 1.0], "observer_east_m": [0.0, 0.0], "observer_north_m": [0.0, 0.0],
            "observer_up_m": [0.0, 0.0], "target_east_m": [1e3, 1e3], "target_north_m": [1e3, 1e3],
            "target_up_m": [5e3, 5e3], "target_heading_deg": [0.0, 0.0], "target_pitch_deg": [90.0, 90.0]} | kw
    with pytest.raises(TrajectoryError, match=match):
        Trajectory.from_samples(cols)


@pytest.mark.parametrize("spec, match", [
    ({"range_m": [4e4, 1.5e4]}, "duration_s is needed"),
    ({"range_m": [4e4, 1.5e4], "duration_s": 0}, "needs a duration"),
    ({"ranges": 3, "duration_s": 1}, "unknown key 'ranges'"),
    ({"range_m": "far", "duration_s": 1}, "range_m: give a number"),
    ({"range_m": [1, 2, 3], "duration_s": 1}, "range_m: give a number"),
    ({"aspect_deg": [0, 95], "duration_s": 1}, "aspect_deg must be within 0..90"),
    ({"range_m": [4e4, 100.0], "duration_s": 1}, "must exceed the height difference"),
    ({"target_altitude_m": float("nan"), "duration_s": 1}, "not finite"),
    ({"observer_altitude_m": 2e4, "duration_s": 1}, "above the observer"),
    ({"duration_s": -1}, "duration_s must be >= 0"),
    ({"file": "x.csv", "range_m": 1}, "file takes no other key"),
    ([1, 2], "must be a mapping"),
])
def test_a_bad_spec_is_one_line_naming_the_key(spec, match):
    with pytest.raises(TrajectoryError, match=match) as e:
        trajectory_from_spec(spec, DEFAULT)
    assert "\n" not in str(e.value)


def test_the_csv_round_trips_and_its_bad_rows_are_named(tmp_path):
    """A CSV of the documented columns reads back as its samples; a missing column, a word, an inf and a file that
    is not there are each one line naming the file (and the row and column)."""
    t = np.array([0.0, 2.0, 4.0])
    rows = [[ti, 0, 0, 10.0, 100.0 * ti, 1e4, 5e3 + 10 * ti, 45.0, 30.0] for ti in t]
    path = tmp_path / "t.csv"
    path.write_text("# a climbing crossing target\n" + ",".join(CSV_COLUMNS) + "\n"
                    + "\n".join(",".join(str(x) for x in r) for r in rows) + "\n")
    tr = read_trajectory_csv(path)
    np.testing.assert_allclose(tr.target_m[:, 2], 5e3 + 10 * t)
    hd, pt = math.radians(45.0), math.radians(30.0)
    np.testing.assert_allclose(tr.axis[1], [math.cos(pt) * math.sin(hd), math.cos(pt) * math.cos(hd), math.sin(pt)])
    spec = tmp_path / "s.yaml"
    spec.write_text("trajectory:\n  file: t.csv\n")
    np.testing.assert_allclose(load_trajectory(spec).time_s, t)  # the file relative to the spec's folder
    bad = tmp_path / "b.csv"
    for text, match in ((",".join(CSV_COLUMNS[:-1]) + "\n1,2,3,4,5,6,7,8\n", "needs the columns"),
                        (",".join(CSV_COLUMNS) + "\n0,0,0,0,0,1e4,5e3,0,fast\n", "row 2: target_pitch_deg is not"),
                        (",".join(CSV_COLUMNS) + "\n0,0,0,0,0,1e4,inf,0,0\n", "row 2: target_up_m is not finite"),
                        (",".join(CSV_COLUMNS) + "\n", "no samples")):
        bad.write_text(text)
        with pytest.raises(TrajectoryError, match=match) as e:
            read_trajectory_csv(bad)
        assert str(bad) in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(TrajectoryError, match="does not exist"):
        read_trajectory_csv(tmp_path / "none.csv")
    (tmp_path / "k.yaml").write_text("file: t.csv\nextra: 1\n")
    with pytest.raises(TrajectoryError, match=r"k\.yaml: file takes no other key"):
        load_trajectory(tmp_path / "k.yaml")


def _cols(n=2, **kw):
    base = {"time_s": np.arange(float(n)), "observer_east_m": np.zeros(n), "observer_north_m": np.zeros(n),
            "observer_up_m": np.zeros(n), "target_east_m": np.full(n, 1e3), "target_north_m": np.full(n, 1e3),
            "target_up_m": np.full(n, 5e3), "target_heading_deg": np.zeros(n), "target_pitch_deg": np.full(n, 90.0)}
    return base | {k: np.asarray(v, float) for k, v in kw.items()}


def test_the_samples_are_held_as_arrays_and_the_axis_as_unit_vectors():
    """Lists in, (N,) and (N, 3) float arrays held; the axis normalised (an axis of 2 or of (0, 3, 4) is a unit
    vector), a vanishing one refused; interpolated between two axes still a unit vector; the velocity at an interior
    sample the next segment's; the default source of samples empty."""
    tr = Trajectory([0, 1], [0, 0, 0, 0, 0, 0], [[1e3, 0, 5e3], [1e3, 2e3, 6e3]], [[0, 0, 2], [0, 3, 4]])
    assert tr.time_s.dtype == float and tr.time_s.shape == (2,)
    assert tr.observer_m.shape == (2, 3) and tr.target_m.shape == (2, 3) and tr.target_m.dtype == float
    np.testing.assert_allclose(tr.axis, [[0, 0, 1], [0, 0.6, 0.8]])
    _, _, ax, _, _ = tr.at([0.5])
    np.testing.assert_allclose(np.linalg.norm(ax, axis=1), 1.0)
    np.testing.assert_allclose(ax[0], np.array([0, 0.3, 0.9]) / np.hypot(0.3, 0.9))
    with pytest.raises(TrajectoryError, match=r"^trajectory: the target axis must be a non-zero vector$"):
        Trajectory([0], [0, 0, 0], [1e3, 0, 5e3], [0, 0, 5e-10])
    three = Trajectory.from_samples(_cols(3, target_north_m=[1e3, 2e3, 6e3]))
    assert three.source == ""
    _, _, _, _, vt = three.at([1.0, 2.0])
    np.testing.assert_allclose(vt[:, 1], [4e3, 4e3])  # at t = 1 the second segment's; at the end the last's
    _, _, _, _, vt0 = three.at([0.0])
    np.testing.assert_allclose(vt0[:, 1], [1e3])


@pytest.mark.parametrize("kw, message", [
    (dict(time_s=[0.0, float("nan")]), "trajectory: time_s holds a non-finite value (NaN or inf)"),
    (dict(observer_east_m=[0.0, float("inf")]), "trajectory: observer position holds a non-finite value (NaN or inf)"),
    (dict(target_up_m=[5e3, float("nan")]), "trajectory: target position holds a non-finite value (NaN or inf)"),
    (dict(target_pitch_deg=[float("nan"), 0.0]), "trajectory: target axis holds a non-finite value (NaN or inf)"),
    (dict(time_s=[1.0, 0.0]), "trajectory: time_s must be strictly increasing"),
    (dict(target_up_m=[5e3, 0.0], observer_up_m=[0.0, 0.0]), "trajectory: the target must be above the observer (the "
     "scene looks up at it); at t = 1 s it is at 0 m, the observer at 0 m"),
    (dict(target_up_m=[5e3, 5e3], observer_up_m=[0.0, 5e3]), "trajectory: the target must be above the observer (the "
     "scene looks up at it); at t = 1 s it is at 5000 m, the observer at 5000 m"),
    (dict(observer_up_m=[-1.0, 0.0]), "trajectory: altitudes must be within 0..100 km"),
    (dict(target_up_m=[5e3, 100e3 + 0.5]), "trajectory: altitudes must be within 0..100 km"),
    (dict(target_pitch_deg=[90.5, 0.0]), "trajectory: target_pitch_deg must be within -90..90"),
])
def test_each_bad_sample_is_its_own_exact_message(kw, message):
    with pytest.raises(TrajectoryError) as e:
        Trajectory.from_samples(_cols(**kw))
    assert str(e.value) == message


@pytest.mark.parametrize("obs, tgt", [((500.0, 0.0), (500.0, 0.0)), ((0.0, 500.0), (0.0, 500.0)),
                                      ((300.0, -200.0), (300.0, -200.0))])
def test_a_target_straight_above_the_observer_is_refused_and_one_half_a_metre_off_is_not(obs, tgt):
    kw = dict(observer_east_m=[obs[0]] * 2, observer_north_m=[obs[1]] * 2, target_east_m=[tgt[0]] * 2,
              target_north_m=[tgt[1]] * 2)
    with pytest.raises(TrajectoryError) as e:
        Trajectory.from_samples(_cols(**kw))
    assert str(e.value) == "trajectory: the target is straight above the observer (no line-of-sight azimuth)"
    g = Trajectory.from_samples(_cols(**(kw | dict(target_east_m=[tgt[0] + 0.5] * 2)))).geometry([0.5])
    assert g.los_azimuth_deg[0] == pytest.approx(90.0) and g.target_altitude_m[0] == 5e3
    assert Trajectory.from_samples(_cols(target_up_m=[100e3] * 2)).target_m[0, 2] == 100e3


def test_a_frame_just_past_the_ends_within_the_clocks_tolerance_is_kept():
    """A frame within 1e-9 of the span (relative to the last time, at least 1e-9 s) past either end is the end's;
    farther, refused with the span and the frame in the message."""
    tr = Trajectory.from_samples(_cols(3, time_s=[0.0, 1.0, 1000.0], target_north_m=[1e3, 2e3, 3e3]))
    obs, tgt, _, _, _ = tr.at([1000.0 + 5e-7, -5e-7])
    np.testing.assert_allclose(tgt[:, 1], [3e3 + 5e-7 * 1e3 / 999, 1e3 - 5e-7 * 1e3], rtol=0, atol=1e-9)
    with pytest.raises(TrajectoryError) as e:
        tr.at([1001.0])
    assert str(e.value) == "trajectory covers 0..1000 s; a frame at 1001..1001 s lies outside it"
    short = Trajectory.from_samples(_cols(2, time_s=[0.0, 0.5]))
    short.at([0.5 + 0.9e-9])
    with pytest.raises(TrajectoryError, match="outside"):
        short.at([0.5 + 1.5e-9])


def test_an_observer_and_a_target_flying_together_keep_their_line_of_sight():
    """Both at 250 m/s east: range and line of sight fixed (the relative velocity is what counts)."""
    t = np.array([0.0, 10.0])
    g = Trajectory.from_samples(_cols(2, time_s=t, observer_east_m=250 * t, target_east_m=1e3 + 250 * t)).geometry([5.0])
    assert g.range_rate_m_s[0] == pytest.approx(0.0, abs=1e-9) and g.los_rate_rad_s[0] == pytest.approx(0.0, abs=1e-12)


def test_the_linear_forms_defaults_refusals_and_source():
    tr = Trajectory.linear(10.0, range_m=(20e3, 10e3), aspect_deg=30.0, target_altitude_m=5e3, observer_altitude_m=500.0)
    np.testing.assert_allclose(tr.observer_m[0], [0.0, 0.0, 500.0])
    assert tr.geometry([0.0]).los_azimuth_deg[0] == pytest.approx(40.0)
    assert tr.source == ("linear over 10 s: range 20000 -> 10000 m, aspect 30 -> 30 deg, target altitude 5000 -> 5000 m, "
                         "observer 500 m, line of sight azimuth 40 deg")
    assert Trajectory.linear(1.0, range_m=2e4, aspect_deg=3.0, target_altitude_m=5e3, source="mine").source == "mine"
    ok = Trajectory.linear(0.0, range_m=2e4, aspect_deg=3.0, target_altitude_m=500.5, observer_altitude_m=500.0)
    assert ok.target_m[0, 2] == 500.5
    for kw, message in (
            (dict(range_m=None), "trajectory range_m: give one value or [start, end], got None"),
            (dict(range_m=[1e4, 2e4, 3e4]), "trajectory range_m: give one value or [start, end], got [10000.0, 20000.0, "
                                            "30000.0]"),
            (dict(duration_s=float("inf")), "trajectory duration must be finite and >= 0 s, got inf"),
            (dict(duration_s=-1.0), "trajectory duration must be finite and >= 0 s, got -1.0"),
            (dict(aspect_deg=(90.5, 10.0)), "trajectory aspect_deg must be within 0..90, got [90.5, 10]"),
            (dict(aspect_deg=(10.0, 90.5)), "trajectory aspect_deg must be within 0..90, got [10, 90.5]"),
            (dict(target_altitude_m=500.0), "trajectory: the target (500 m) must stay above the observer (500 m)"),
            (dict(range_m=4500.0), "trajectory range_m must exceed the height difference at every time (range [4500, "
                                   "4500] m, target 5000..5000 m, observer 500 m)"),
            (dict(duration_s=0.0, range_m=(2e4, 1e4)), "trajectory: a changing range, aspect or altitude needs a "
                                                        "duration > 0 s")):
        call = dict(duration_s=10.0, range_m=2e4, aspect_deg=30.0, target_altitude_m=5e3, observer_altitude_m=500.0)
        call |= kw
        with pytest.raises(TrajectoryError) as e:
            Trajectory.linear(call.pop("duration_s"), **call)
        assert str(e.value) == message, kw


def test_the_spec_passes_every_key_and_the_callers_duration(tmp_path, monkeypatch):
    """Each key of the linear form reaches the trajectory (the target's altitude, the observer's, the azimuth), the
    caller's duration stands in for a missing one, a file is relative to the spec's folder or else to the working
    folder; a bool or a word where a number belongs, and unknown keys, are named exactly."""
    import dataclasses
    tr = trajectory_from_spec({"range_m": [3e4, 2e4], "target_altitude_m": [3e3, 6e3], "observer_altitude_m": 200.0,
                               "los_azimuth_deg": 123.0}, DEFAULT, duration_s=10.0)
    g = tr.geometry([10.0])
    assert g.target_altitude_m[0] == pytest.approx(6e3) and g.observer_altitude_m[0] == 200.0
    assert g.los_azimuth_deg[0] == pytest.approx(123.0) and tr.time_s[-1] == 10.0
    for bad, message in (({"observer_altitude_m": True, "duration_s": 1}, "trajectory observer_altitude_m: must be a finite number, got "
                                                         "True"),
                         ({"los_azimuth_deg": "north", "duration_s": 1}, "trajectory los_azimuth_deg: must be a finite number, got "
                                                        "'north'"),
                         ({"speed": 3}, "trajectory: unknown key 'speed'; valid: range_m, aspect_deg, target_altitude_m, "
                                        "observer_altitude_m, los_azimuth_deg, duration_s, file"),
                         ({"file": "t.csv", "range_m": 1, "aspect_deg": 2}, "trajectory: file takes no other key, got "
                                                                             "aspect_deg, range_m"),
                         ({"range_m": [3e4, 2e4]}, "trajectory: duration_s is needed (the time over which the values "
                                                   "go from start to end)")):
        with pytest.raises(TrajectoryError) as e:
            trajectory_from_spec(bad, DEFAULT)
        assert str(e.value) == message
    cols = ",".join(CSV_COLUMNS) + "\n0,0,0,0,1000,1000,5000,0,90\n1,0,0,0,1000,2000,5000,0,90\n"
    (tmp_path / "here.csv").write_text(cols)
    monkeypatch.chdir(tmp_path)
    assert trajectory_from_spec({"file": "here.csv"}).source == "samples of here.csv"
    sc = dataclasses.replace(DEFAULT, ground_range_m=3e3, target_altitude_m=4e3).with_consistent_geometry(
        {"ground_range_m"})
    (tmp_path / "d.yaml").write_text("aspect_deg: [10, 20]\n")
    tr = load_trajectory(tmp_path / "d.yaml", sc, duration_s=7.0)
    assert tr.time_s[-1] == 7.0 and tr.geometry([0.0]).range_m[0] == pytest.approx(5e3)
    with pytest.raises(TrajectoryError) as e:
        load_trajectory(tmp_path / "none.yaml")
    assert str(e.value) == f"trajectory spec {tmp_path / 'none.yaml'} does not exist"
    (tmp_path / "self.yaml").write_text("file: self.yaml\n")
    with pytest.raises(TrajectoryError) as e:
        load_trajectory(tmp_path / "self.yaml")
    assert str(e.value).startswith(f"trajectory file {tmp_path / 'self.yaml'} needs the columns time_s, ")
    with pytest.raises(TrajectoryError) as e:
        read_trajectory_csv(tmp_path / "none.csv")
    assert str(e.value) == f"trajectory file {tmp_path / 'none.csv'} does not exist"


def test_samples_missing_a_column_are_named():
    cols = _cols()
    del cols["target_pitch_deg"], cols["observer_up_m"]
    with pytest.raises(TrajectoryError) as e:
        Trajectory.from_samples(cols)
    assert str(e.value) == ("trajectory: missing column(s) observer_up_m, target_pitch_deg (need "
                            + ", ".join(CSV_COLUMNS) + ")")


def test_an_omitted_aspect_is_the_vertical_missiles_at_every_time():
    """aspect_deg None (a spec that omits it): the axis vertical, so the aspect is the elevation at every time while
    the range and altitude change (a constant aspect would tilt the missile as the elevation moved)."""
    tr = Trajectory.linear(10.0, range_m=(15e3, 25e3), aspect_deg=None, target_altitude_m=(13e3, 14e3))
    g = tr.geometry(np.linspace(0.0, 10.0, 11))
    assert np.ptp(g.elevation_deg) > 10.0
    np.testing.assert_allclose(g.aspect_deg, g.elevation_deg, atol=1e-9)
    np.testing.assert_allclose(tr.axis, np.tile([0.0, 0.0, 1.0], (len(tr.time_s), 1)), atol=0)
    assert "vertical" in tr.source
    from mitsuba_ir.io.trajectory import trajectory_from_spec

    g2 = trajectory_from_spec({"range_m": [15e3, 25e3], "duration_s": 10.0}).geometry([0.0, 10.0])
    np.testing.assert_allclose(g2.aspect_deg, g2.elevation_deg, atol=1e-9)
