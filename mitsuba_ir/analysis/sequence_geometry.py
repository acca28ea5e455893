"""A moving sequence's geometry: each frame's engagement from the spec's ``trajectory:``, and the frames grouped into
geometry blocks that share one render per band.

A block is a set of frames whose target image differs from the block's reference frame by at most
``geometry_tolerance_px`` FPA pixels in length (the image scales as 1/range: the missile's length in pixels is
L / (IFOV R)) and whose line of sight's elevation differs by at most ``geometry_tolerance_deg`` (the scene's missile
stands vertical, so its aspect is that elevation). Each block is rendered once per band at its reference frame's
engagement (range, altitudes, line-of-sight azimuth; the atmosphere of that path from the spec's ``atmosphere``
source), and every frame of the block is that render's fixed-geometry forward map at the frame's temperatures. The
estimated frames are references themselves, so a retrieval's model is its frame's own render.

Units: SI (m, s); angles in degrees where named ``_deg``; image sizes in FPA pixels.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from mitsuba_ir.io.trajectory import trajectory_from_spec
from mitsuba_ir.physics.trajectory import EngagementGeometry, Trajectory, TrajectoryError

#: the largest change of the target image's length [FPA px] and of the elevation [deg] within a geometry block
GEOMETRY_TOLERANCE_PX = 0.25
GEOMETRY_TOLERANCE_DEG = 0.25
#: the most geometry blocks a sequence may have: each holds a render and its set-up per band, ~35 MB a band at the
#: sequence's defaults (2.07 GB for 30 blocks of two bands, docs/benchmarks.md), and costs ~1.5 CPU s a band to make
MAX_GEOMETRY_BLOCKS = 64


@dataclasses.dataclass(frozen=True)
class GeometryBlocks:
    """Frames grouped into geometry blocks: ``reference[b]`` the frame whose engagement block ``b`` renders,
    ``block[i]`` the block of frame ``i``."""

    reference: np.ndarray
    block: np.ndarray

    def __len__(self) -> int:
        return len(self.reference)


def engagement_geometry(spec, sc) -> EngagementGeometry | None:
    """Each frame's engagement (:class:`~mitsuba_ir.physics.trajectory.EngagementGeometry` at the frame times) from
    the spec's ``trajectory`` (the linear form's duration the dwell), or None without one. Raises ValueError (one
    line naming the key) for a trajectory that cannot be used, or one whose missile is not vertical.

    Parameters
    ----------
    spec : SequenceSpec
        The sequence.
    sc : Scenario
        The linear form's defaults (a ``file`` is as :func:`~mitsuba_ir.analysis.sequence.load_spec` resolved it).

    Returns
    -------
    EngagementGeometry or None
    """
    tr = spec_trajectory(spec, sc)
    if tr is None:
        return None
    try:
        g = tr.geometry(spec.frame_times())
    except TrajectoryError as exc:  # its messages begin with "trajectory", the spec's key
        raise ValueError(f"sequence {exc}") from None
    off = np.abs(g.aspect_deg - g.elevation_deg)
    if np.any(off > spec.geometry_tolerance_deg):
        i = int(np.argmax(off))
        raise ValueError(f"sequence trajectory: the scene's missile stands vertical, so its aspect is the line of "
                         f"sight's elevation; at t = {g.time_s[i]:g} s the trajectory's aspect is "
                         f"{g.aspect_deg[i]:.3f} deg and its elevation {g.elevation_deg[i]:.3f} deg (more than "
                         f"geometry_tolerance_deg {spec.geometry_tolerance_deg:g} apart)")
    return g


def spec_trajectory(spec, sc) -> Trajectory | None:
    """The spec's :class:`~mitsuba_ir.physics.trajectory.Trajectory` (the linear form over the dwell), None without
    one; ValueError naming the key.

    Parameters
    ----------
    spec : SequenceSpec
        The sequence.
    sc : Scenario
        The linear form's defaults.

    Returns
    -------
    Trajectory or None
    """
    if spec.trajectory is None:
        return None
    try:
        return trajectory_from_spec(spec.trajectory, sc, duration_s=float(spec.dwell_s))
    except TrajectoryError as exc:  # its messages begin with "trajectory", the spec's key
        raise ValueError(f"sequence {exc}") from None


def los_rate_fpa(spec, sc) -> np.ndarray:
    """(n_frames, 2) the line of sight's angular rate at each frame on the focal plane's axes, (x along a row, y down
    a column) [rad s-1] (:class:`~mitsuba_ir.config.motion.Motion`'s convention): the rate of the unit vector from
    the observer to the target, on the image's horizontal (the line of sight x the vertical) and its up (the scene's
    missile stands along the columns); zeros without a trajectory. What a camera that holds its line of sight during
    each exposure (``camera_pointing: step_stare``) smears the target by.

    Parameters
    ----------
    spec : SequenceSpec
        The sequence.
    sc : Scenario
        The linear form's defaults.

    Returns
    -------
    ndarray, shape (n_frames, 2)
        [rad s-1].
    """
    tr = spec_trajectory(spec, sc)
    t = spec.frame_times()
    if tr is None:
        return np.zeros((len(t), 2))
    obs, tgt, _, vo, vt = tr.at(t)
    d = tgt - obs
    rng = np.linalg.norm(d, axis=1, keepdims=True)
    u = d / rng
    du = (vt - vo) / rng  # d u / dt on the axes across the line of sight (its part along u projects to 0)
    right = np.cross(u, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right, axis=1, keepdims=True)
    up = np.cross(right, u)
    return np.column_stack([np.sum(du * right, axis=1), -np.sum(du * up, axis=1)])


def tracking_offsets(spec, sc) -> np.ndarray:
    """(n_frames, 2) the target's angle from the camera's boresight at each frame (x along a row, y down a column)
    [rad] by the tracker's error: it points where the target was ``spec.tracking_lag_s`` ago, so the target leads
    the boresight by its line-of-sight rate (:func:`los_rate_fpa`) x the lag (first order in the lag: the rate
    changes by far less over a tracker's lag than over a frame), plus the constant ``spec.tracking_bias_urad``.

    Parameters
    ----------
    spec : SequenceSpec
        The sequence.
    sc : Scenario
        The linear form's defaults.

    Returns
    -------
    ndarray, shape (n_frames, 2)
        [rad].
    """
    bias = np.asarray(spec.tracking_bias_urad, float) * 1e-6
    return los_rate_fpa(spec, sc) * float(spec.tracking_lag_s) + bias[None, :]


def smear_px(rate_rad_s, integration_time_s: float, sc) -> np.ndarray:
    """The smear's length [FPA px] of a line-of-sight rate (n, 2) [rad s-1] over an exposure [s].

    Parameters
    ----------
    rate_rad_s : ndarray, shape (n, 2)
        [rad s-1].
    integration_time_s : float
        [s].
    sc : Scenario
        The camera (its IFOV).

    Returns
    -------
    ndarray, shape (n,)
        [FPA px].
    """
    return np.hypot(*np.asarray(rate_rad_s, float).T) * float(integration_time_s) / float(sc.ifov_rad)


def image_length_px(range_m, sc) -> np.ndarray:
    """The target's length in FPA pixels at ``range_m`` [m] (unforeshortened: L / (IFOV R)).

    Parameters
    ----------
    range_m : array_like
        [m].
    sc : Scenario
        The target and the camera.

    Returns
    -------
    ndarray
        [FPA px].
    """
    return float(sc.target_length_m) / (float(sc.ifov_rad) * np.asarray(range_m, float))


def geometry_blocks(geom: EngagementGeometry, sc, tolerance_px: float = GEOMETRY_TOLERANCE_PX,
                    tolerance_deg: float = GEOMETRY_TOLERANCE_DEG, references=(), smear=None) -> GeometryBlocks:
    """The frames' geometry blocks: ``references`` (e.g. the estimated frames) are blocks' references; every frame
    joins the nearest reference in time whose image length and elevation (and, given ``smear``, its smear's length
    [FPA px] per frame) are within the tolerances of its own, and a frame that has none becomes a reference (in time
    order).

    Parameters
    ----------
    geom : EngagementGeometry
        The frames' engagement.
    sc : Scenario
        The target and the camera (:func:`image_length_px`).
    tolerance_px : float
        [FPA px].
    tolerance_deg : float
        [deg].
    references : sequence of int
        Frames that must be references.
    smear : ndarray, shape (n_frames,), optional
        Each frame's smear [FPA px] (a step-staring camera's: :func:`smear_px`).

    Returns
    -------
    GeometryBlocks
    """
    n = len(geom)
    length = image_length_px(geom.range_m, sc)
    el = np.asarray(geom.elevation_deg, float)
    refs = {int(i) % n for i in references}

    sm = np.zeros(n) if smear is None else np.asarray(smear, float)

    def near(i, r):
        return (abs(length[i] - length[r]) <= tolerance_px and abs(el[i] - el[r]) <= tolerance_deg
                and abs(sm[i] - sm[r]) <= tolerance_px)

    for i in range(n):  # in time order: a frame no reference is near becomes one
        if not any(near(i, r) for r in refs):
            refs.add(i)
    refs = sorted(refs)
    block = np.array([refs.index(min((r for r in refs if near(i, r)), key=lambda r: (abs(r - i), r)))
                      for i in range(n)])
    return GeometryBlocks(np.array(refs), block)


def block_scenario(geom: EngagementGeometry, i: int, sc):
    """The scenario of frame ``i``'s engagement: its range, altitudes and line-of-sight azimuth on ``sc``.

    Parameters
    ----------
    geom : EngagementGeometry
        The frames' engagement.
    i : int
        The frame.
    sc : Scenario
        The rest of the scenario.

    Returns
    -------
    Scenario
    """
    return dataclasses.replace(sc, target_distance_m=float(geom.range_m[i]),
                               ground_range_m=float(geom.ground_range_m[i]),
                               target_altitude_m=float(geom.target_altitude_m[i]),
                               observer_altitude_m=float(geom.observer_altitude_m[i]),
                               los_azimuth_deg=float(geom.los_azimuth_deg[i]))


#: the per-frame geometry the sequence's netCDF carries as coordinates on ``time`` (name -> (units, long name))
FRAME_COORDS = {
    "range_m": ("m", "observer-to-target range"),
    "elevation_deg": ("degree", "line of sight's elevation"),
    "aspect_deg": ("degree", "target aspect (0 broadside)"),
    "los_azimuth_deg": ("degree", "line of sight's azimuth, east of north"),
    "target_altitude_m": ("m", "target altitude"),
    "observer_altitude_m": ("m", "observer altitude"),
}


def frame_coordinates(geom: EngagementGeometry | None, sc, n: int) -> dict:
    """{name: (n,) values} of :data:`FRAME_COORDS` per frame (a still sequence: the scenario's at every frame).

    Parameters
    ----------
    geom : EngagementGeometry or None
        The frames' engagement.
    sc : Scenario
        The still engagement.
    n : int
        Frames [1].

    Returns
    -------
    dict of str to ndarray
    """
    if geom is None:
        still = {"range_m": sc.target_distance_m, "elevation_deg": sc.elevation_deg, "aspect_deg": sc.elevation_deg,
                 "los_azimuth_deg": sc.los_azimuth_deg, "target_altitude_m": sc.target_altitude_m,
                 "observer_altitude_m": sc.observer_altitude_m}
        return {k: np.full(n, float(v)) for k, v in still.items()}
    return {k: np.asarray(getattr(geom, k), float) for k in FRAME_COORDS}
