"""Observer and target on trajectories, and the engagement's geometry at each frame, derived in one place.

A :class:`Trajectory` holds time-tagged samples [s] of the observer's and the target's positions in a local
east-north-up frame [m] (flat Earth, as the scene's camera: z is the altitude) and the target's axis (a unit vector,
tail to nose), interpolated linearly in time (the axis normalised after). :meth:`Trajectory.geometry` gives each
frame's :class:`EngagementGeometry`: range, elevation, aspect, line-of-sight azimuth, the sun's angles against the
line of sight, and the rates a tracking camera sees. Two constructors:

- :meth:`Trajectory.linear`: range, aspect and target altitude each linear in time from a start to an end value
  (any of them constant), the observer fixed, the target on a fixed line-of-sight azimuth -- the sequence spec's
  ``trajectory: {range_m: [start, end], aspect_deg: [...], target_altitude_m: [...]}``;
- :meth:`Trajectory.from_samples`: any motion, sampled (a CSV of :data:`CSV_COLUMNS`, read by
  :func:`mitsuba_ir.io.trajectory.read_trajectory_csv`).

Conventions. ``elevation_deg``: the line of sight from the observer to the target above the horizontal (the scene's
elevation; flat Earth). ``aspect_deg``: the angle between the line of sight and the plane normal to the target's
axis, in [0, 90]: 0 broadside (the whole side wall seen; its projected area 2 r L), 90 nose- or tail-on; the
cylinder's side then projects to 2 r L cos(aspect). A vertical missile seen at elevation e has aspect e (the
scene's default view: 61.6 deg). ``los_azimuth_deg``: the line of sight's horizontal direction, east of north.
``sun_relative_azimuth_deg``: the sun's azimuth minus the line of sight's, in (-180, 180]. ``los_rate_rad_s``: the
line of sight's angular rate |d u / dt| (u the unit vector observer -> target), what a camera tracking the target
slews at; ``range_rate_m_s``: d range / dt (> 0 receding). Rates are the derivatives of the interpolated (piecewise
linear) motion, evaluated analytically per segment.

Units: SI (m, s), angles in degrees where named ``_deg``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: the columns of a sampled trajectory (CSV): time, the observer's and the target's positions (east, north, up) and
#: the target axis' heading (east of north) and pitch (above the horizontal; 90 = vertical, nose up)
CSV_COLUMNS = ("time_s", "observer_east_m", "observer_north_m", "observer_up_m", "target_east_m", "target_north_m",
               "target_up_m", "target_heading_deg", "target_pitch_deg")


#: samples of a :meth:`Trajectory.linear` motion, and the largest relative error of the range interpolated between
#: them (measured on 40 -> 15 km climbing 3 -> 6 km in 30 s: 9e-8, the aspect within 2e-5 deg;
#: ``tests/unit/physics/test_trajectory.py``)
LINEAR_SAMPLES = 1025
LINEAR_RANGE_ERROR = 1e-6


class TrajectoryError(ValueError):
    """A trajectory that cannot be used; the message names what is wrong."""


@dataclass(frozen=True)
class EngagementGeometry:
    """The engagement at each frame (arrays over the frames' times).

    Attributes
    ----------
    time_s : ndarray
        [s].
    range_m, ground_range_m : ndarray
        Observer -> target distance and its horizontal part [m].
    elevation_deg : ndarray
        The line of sight above the horizontal at the observer [deg].
    aspect_deg : ndarray
        Line of sight against the plane normal to the target's axis [deg] (0 broadside, 90 nose/tail-on).
    los_azimuth_deg : ndarray
        The line of sight's azimuth, east of north, in [0, 360) [deg].
    observer_altitude_m, target_altitude_m : ndarray
        [m].
    los_rate_rad_s : ndarray
        The line of sight's angular rate [rad s-1].
    range_rate_m_s : ndarray
        d range / dt [m s-1].
    sun_zenith_deg, sun_relative_azimuth_deg : ndarray or None
        The sun's zenith angle and its azimuth minus the line of sight's [deg] (None: no sun).
    """

    time_s: np.ndarray
    range_m: np.ndarray
    ground_range_m: np.ndarray
    elevation_deg: np.ndarray
    aspect_deg: np.ndarray
    los_azimuth_deg: np.ndarray
    observer_altitude_m: np.ndarray
    target_altitude_m: np.ndarray
    los_rate_rad_s: np.ndarray
    range_rate_m_s: np.ndarray
    sun_zenith_deg: np.ndarray | None = None
    sun_relative_azimuth_deg: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.time_s)

    def frame(self, i: int) -> dict:
        """Frame ``i``'s values (floats), e.g. for a render header.

        Parameters
        ----------
        i : int
            The frame.

        Returns
        -------
        dict
            {name: value} of the fields present.
        """
        return {k: float(v[i]) for k, v in vars(self).items() if v is not None}


@dataclass(frozen=True)
class Trajectory:
    """Time-tagged samples of the observer and the target (see the module's conventions).

    Attributes
    ----------
    time_s : ndarray, shape (N,)
        Strictly increasing [s].
    observer_m, target_m : ndarray, shape (N, 3)
        East, north, up [m].
    axis : ndarray, shape (N, 3)
        The target's axis, tail to nose (unit vectors).
    source : str
        Where it came from (written into headers).
    """

    time_s: np.ndarray
    observer_m: np.ndarray
    target_m: np.ndarray
    axis: np.ndarray
    source: str = ""

    def __post_init__(self):
        t = np.asarray(self.time_s, float).ravel()
        obs, tgt, ax = (np.asarray(a, float).reshape(-1, 3) if np.size(a) % 3 == 0 else None
                        for a in (self.observer_m, self.target_m, self.axis))
        if any(a is None or len(a) != len(t) for a in (obs, tgt, ax)):
            raise TrajectoryError(f"trajectory: the observer, target and axis need one (east, north, up) per time "
                                  f"({len(t)} times)")
        if len(t) < 1:
            raise TrajectoryError("trajectory: needs at least one sample")
        for name, a in (("time_s", t), ("observer position", obs), ("target position", tgt), ("target axis", ax)):
            if not np.all(np.isfinite(a)):
                raise TrajectoryError(f"trajectory: {name} holds a non-finite value (NaN or inf)")
        if np.any(np.diff(t) <= 0):
            raise TrajectoryError("trajectory: time_s must be strictly increasing")
        norm = np.linalg.norm(ax, axis=1)
        if np.any(norm < 1e-9):
            raise TrajectoryError("trajectory: the target axis must be a non-zero vector")
        if np.any(tgt[:, 2] <= obs[:, 2]):
            i = int(np.argmax(tgt[:, 2] <= obs[:, 2]))
            raise TrajectoryError(f"trajectory: the target must be above the observer (the scene looks up at it); at "
                                  f"t = {t[i]:g} s it is at {tgt[i, 2]:g} m, the observer at {obs[i, 2]:g} m")
        if np.any(obs[:, 2] < 0) or np.any(tgt[:, 2] > 100e3):
            raise TrajectoryError("trajectory: altitudes must be within 0..100 km")
        if np.any(np.hypot(tgt[:, 0] - obs[:, 0], tgt[:, 1] - obs[:, 1]) <= 0):
            raise TrajectoryError("trajectory: the target is straight above the observer (no line-of-sight azimuth)")
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "observer_m", obs)
        object.__setattr__(self, "target_m", tgt)
        object.__setattr__(self, "axis", ax / norm[:, None])

    @classmethod
    def linear(cls, duration_s: float, range_m=None, aspect_deg=None, target_altitude_m=None,
               observer_altitude_m: float = 0.0, los_azimuth_deg: float = 40.0, source: str = "") -> Trajectory:
        """Range, aspect and target altitude each linear in time over ``duration_s`` [s] from t = 0: each a
        (start, end) pair or one value (constant); the observer fixed at ``observer_altitude_m`` [m], the target
        on the line-of-sight azimuth ``los_azimuth_deg`` [deg], its axis in the vertical plane of the line of
        sight (tilted from the vertical towards the observer by aspect - elevation: at aspect = elevation the
        missile stands vertical, the scene's default).

        Parameters
        ----------
        duration_s : float
            [s] (> 0; 0 only when nothing changes).
        range_m, aspect_deg, target_altitude_m : float or (float, float)
            [m], [deg], [m]; ``aspect_deg`` None: the missile vertical (its aspect the elevation at every time).
        observer_altitude_m : float
            [m].
        los_azimuth_deg : float
            [deg].
        source : str
            A description.

        Returns
        -------
        Trajectory
        """
        pairs = {}
        vertical = aspect_deg is None  # the missile stands vertical: its aspect is the elevation at every time
        for name, v in (("range_m", range_m), ("aspect_deg", 0.0 if vertical else aspect_deg),
                        ("target_altitude_m", target_altitude_m)):
            a = np.atleast_1d(np.asarray(v, float)) if v is not None else None
            if a is None or a.size not in (1, 2):
                raise TrajectoryError(f"trajectory {name}: give one value or [start, end], got {v!r}")
            if not np.all(np.isfinite(a)):
                raise TrajectoryError(f"trajectory {name}: non-finite value {v!r}")
            pairs[name] = (float(a[0]), float(a[-1]))
        if not (math.isfinite(duration_s) and duration_s >= 0):
            raise TrajectoryError(f"trajectory duration must be finite and >= 0 s, got {duration_s!r}")
        moving = any(a != b for a, b in pairs.values())
        if moving and duration_s <= 0:
            raise TrajectoryError("trajectory: a changing range, aspect or altitude needs a duration > 0 s")
        (r0, r1), (a0, a1), (h0, h1) = pairs["range_m"], pairs["aspect_deg"], pairs["target_altitude_m"]
        if not (0.0 <= a0 <= 90.0 and 0.0 <= a1 <= 90.0):
            raise TrajectoryError(f"trajectory aspect_deg must be within 0..90, got [{a0:g}, {a1:g}]")
        # range, aspect and altitude are linear in time, the positions are not (ground = sqrt(R^2 - dh^2)): sampled
        # at LINEAR_SAMPLES times, their linear interpolation holds the range to LINEAR_RANGE_ERROR (tested)
        n = LINEAR_SAMPLES if moving else 1
        t = np.linspace(0.0, float(duration_s), n) if moving else np.zeros(1)
        f = t / duration_s if moving else np.zeros(1)
        rng, asp, hgt = r0 + (r1 - r0) * f, a0 + (a1 - a0) * f, h0 + (h1 - h0) * f
        dh = hgt - observer_altitude_m
        if np.any(dh <= 0):
            raise TrajectoryError(f"trajectory: the target ({min(h0, h1):g} m) must stay above the observer "
                                  f"({observer_altitude_m:g} m)")
        if np.any(rng <= dh):
            raise TrajectoryError(f"trajectory range_m must exceed the height difference at every time (range "
                                  f"[{r0:g}, {r1:g}] m, target {h0:g}..{h1:g} m, observer {observer_altitude_m:g} m)")
        ground = np.sqrt(rng ** 2 - dh ** 2)
        az = math.radians(los_azimuth_deg)
        hvec = np.array([math.sin(az), math.cos(az), 0.0])  # horizontal, observer -> target
        obs = np.tile([0.0, 0.0, float(observer_altitude_m)], (len(t), 1))
        tgt = obs + ground[:, None] * hvec[None, :]
        tgt[:, 2] = hgt
        el = np.arctan2(dh, ground)
        los = np.cos(el)[:, None] * hvec[None, :] + np.sin(el)[:, None] * np.array([0.0, 0.0, 1.0])[None, :]
        perp = -np.sin(el)[:, None] * hvec[None, :] + np.cos(el)[:, None] * np.array([0.0, 0.0, 1.0])[None, :]
        a = np.radians(asp)[:, None]
        axis = np.sin(a) * los + np.cos(a) * perp  # axis . los = sin(aspect); at aspect = el: vertical
        if vertical:
            axis = np.tile([0.0, 0.0, 1.0], (len(t), 1))
        aspect = "vertical (the elevation)" if vertical else f"{a0:g} -> {a1:g} deg"
        src = source or (f"linear over {duration_s:g} s: range {r0:g} -> {r1:g} m, aspect {aspect}, "
                         f"target altitude {h0:g} -> {h1:g} m, observer {observer_altitude_m:g} m, line of sight "
                         f"azimuth {los_azimuth_deg:g} deg")
        return cls(t, obs, tgt, axis, src)

    @classmethod
    def from_samples(cls, columns: dict, source: str = "") -> Trajectory:
        """A trajectory from the columns of :data:`CSV_COLUMNS` (arrays of equal length).

        Parameters
        ----------
        columns : dict
            {column: array}.
        source : str
            A description (e.g. the file's name).

        Returns
        -------
        Trajectory
        """
        missing = [c for c in CSV_COLUMNS if c not in columns]
        if missing:
            raise TrajectoryError(f"trajectory: missing column(s) {', '.join(missing)} (need {', '.join(CSV_COLUMNS)})")
        c = {k: np.asarray(columns[k], float) for k in CSV_COLUMNS}
        hd, pt = np.radians(c["target_heading_deg"]), np.radians(c["target_pitch_deg"])
        if np.any(np.abs(c["target_pitch_deg"]) > 90):
            raise TrajectoryError("trajectory: target_pitch_deg must be within -90..90")
        axis = np.column_stack([np.cos(pt) * np.sin(hd), np.cos(pt) * np.cos(hd), np.sin(pt)])
        obs = np.column_stack([c["observer_east_m"], c["observer_north_m"], c["observer_up_m"]])
        tgt = np.column_stack([c["target_east_m"], c["target_north_m"], c["target_up_m"]])
        return cls(c["time_s"], obs, tgt, axis, source)

    def at(self, t) -> tuple:
        """(observer (M, 3), target (M, 3), axis (M, 3), their velocities (M, 3) x 2) at times ``t`` [s]: linear
        interpolation between the samples (the velocity that of the segment; at a sample the next segment's, at
        the last sample the last segment's).
        Raises TrajectoryError for a time outside the samples.

        Parameters
        ----------
        t : array_like
            [s].

        Returns
        -------
        tuple of ndarray
            Positions [m], unit axes, velocities [m s-1].
        """
        t = np.atleast_1d(np.asarray(t, float))
        ts = self.time_s
        if not np.all(np.isfinite(t)):
            raise TrajectoryError("trajectory: a frame time is not finite")
        if len(ts) == 1:  # one sample: a still engagement, the same at every time
            zero = np.zeros((len(t), 3))
            return (*(np.repeat(a[:1], len(t), axis=0) for a in (self.observer_m, self.target_m, self.axis)), zero,
                    zero)
        tol = 1e-9 * max(1.0, abs(ts[-1]))
        if np.any(t < ts[0] - tol) or np.any(t > ts[-1] + tol):
            raise TrajectoryError(f"trajectory covers {ts[0]:g}..{ts[-1]:g} s; a frame at {t.min():g}..{t.max():g} s "
                                  "lies outside it")
        k = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2)
        w = ((t - ts[k]) / (ts[k + 1] - ts[k]))[:, None]
        dt = (ts[k + 1] - ts[k])[:, None]

        def lerp(a):
            return a[k] * (1 - w) + a[k + 1] * w, (a[k + 1] - a[k]) / dt

        obs, vo = lerp(self.observer_m)
        tgt, vt = lerp(self.target_m)
        ax, _ = lerp(self.axis)
        return obs, tgt, ax / np.linalg.norm(ax, axis=1, keepdims=True), vo, vt

    def geometry(self, t, sun=None) -> EngagementGeometry:
        """The engagement at times ``t`` [s] (see the module's conventions); ``sun``: a
        :class:`mitsuba_ir.physics.sun.SunPosition` (its angles at every frame: a short engagement) or None.

        Parameters
        ----------
        t : array_like
            [s].
        sun : SunPosition, optional
            The sun.

        Returns
        -------
        EngagementGeometry
        """
        t = np.atleast_1d(np.asarray(t, float))
        obs, tgt, ax, vo, vt = self.at(t)
        d = tgt - obs
        rng = np.linalg.norm(d, axis=1)
        u = d / rng[:, None]
        ground = np.hypot(d[:, 0], d[:, 1])
        el = np.degrees(np.arctan2(d[:, 2], ground))
        az = np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 360.0
        aspect = np.degrees(np.arcsin(np.clip(np.abs(np.sum(ax * u, axis=1)), 0.0, 1.0)))
        vrel = vt - vo
        rdot = np.sum(vrel * u, axis=1)
        perp = vrel - rdot[:, None] * u
        rate = np.linalg.norm(perp, axis=1) / rng
        sz = sra = None
        if sun is not None:
            sz = np.full(len(t), float(sun.zenith_deg))
            sra = (float(sun.azimuth_deg) - az + 180.0) % 360.0 - 180.0
            sra = np.where(sra == -180.0, 180.0, sra)
        return EngagementGeometry(t, rng, ground, el, aspect, az, obs[:, 2].copy(), tgt[:, 2].copy(), rate, rdot, sz,
                                  sra)
