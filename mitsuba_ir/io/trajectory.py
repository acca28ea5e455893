"""A trajectory from its spec (the sequence spec's ``trajectory:`` block, or a YAML file holding one) or from a CSV
of samples.

The spec is one of two forms (every key checked: an unknown key, a wrong type, NaN or inf is one line naming it):

- linear in time: any of ``range_m: [start, end]``, ``aspect_deg: [start, end]``, ``target_altitude_m: [start, end]``
  (each also a single value: constant; an omitted one is the scenario's: its slant range, its target altitude; an
  omitted aspect is the vertical missile's, the elevation at every time), with ``observer_altitude_m`` and ``los_azimuth_deg``
  (default the scenario's) and ``duration_s`` (where the caller has none: a sequence's is its dwell);
- sampled: ``file: PATH.csv`` (relative to the spec's folder), the columns of
  :data:`mitsuba_ir.physics.trajectory.CSV_COLUMNS` with a header row (``#`` comments allowed): time [s], the
  observer's and the target's east, north, up positions [m] in a local flat-Earth frame, the target axis' heading
  (east of north) and pitch (above the horizontal; 90 = vertical) [deg].
"""
from __future__ import annotations

import math
from pathlib import Path

from mitsuba_ir.config.scenario import DEFAULT, Scenario
from mitsuba_ir.physics.trajectory import CSV_COLUMNS, Trajectory, TrajectoryError

#: the linear form's keys and what each may be
LINEAR_KEYS = ("range_m", "aspect_deg", "target_altitude_m", "observer_altitude_m", "los_azimuth_deg", "duration_s")


def read_trajectory_csv(path) -> Trajectory:
    """A sampled trajectory from a CSV of :data:`~mitsuba_ir.physics.trajectory.CSV_COLUMNS`.

    Parameters
    ----------
    path : str or Path
        The CSV file.

    Returns
    -------
    Trajectory

    Raises
    ------
    TrajectoryError
        A missing file or column, a value that is not a finite number (naming the file and the row), a
        trajectory that cannot be used.
    """
    from mitsuba_ir.io.files import read_csv_rows  # lazy: io.files loads NumPy, the command line's --help does not

    p = Path(path)
    cols = {c: [] for c in CSV_COLUMNS}
    try:
        rows = read_csv_rows(p, CSV_COLUMNS, "trajectory file")
    except ValueError as exc:  # missing, or a column missing
        raise TrajectoryError(str(exc)) from None
    for i, row in enumerate(rows, start=2):
        for c in CSV_COLUMNS:
            try:
                v = float(row[c])
            except (TypeError, ValueError):
                raise TrajectoryError(f"trajectory file {p} row {i}: {c} is not a number") from None
            if not math.isfinite(v):
                raise TrajectoryError(f"trajectory file {p} row {i}: {c} is not finite ({row[c]})")
            cols[c].append(v)
    if not cols["time_s"]:
        raise TrajectoryError(f"trajectory file {p}: no samples")
    try:
        return Trajectory.from_samples(cols, source=f"samples of {p.name}")
    except TrajectoryError as exc:
        raise TrajectoryError(f"trajectory file {p}: {str(exc).removeprefix('trajectory: ')}") from None


def _pair(spec: dict, name: str):
    """A linear key's value: one number or [start, end], finite (TrajectoryError naming it)."""
    v = spec[name]
    vals = v if isinstance(v, (list, tuple)) else [v]
    if not 1 <= len(vals) <= 2 or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in vals):
        raise TrajectoryError(f"trajectory {name}: give a number or [start, end], got {v!r}")
    if not all(math.isfinite(x) for x in vals):
        raise TrajectoryError(f"trajectory {name}: not finite, got {v!r}")
    return tuple(float(x) for x in vals)


def _number(spec: dict, name: str, default: float) -> float:
    v = spec.get(name, default)
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
        raise TrajectoryError(f"trajectory {name}: must be a finite number, got {v!r}")
    return float(v)


def trajectory_from_spec(spec, scenario: Scenario = DEFAULT, duration_s: float | None = None,
                         base_dir: Path | None = None) -> Trajectory:
    """The :class:`~mitsuba_ir.physics.trajectory.Trajectory` of a spec (see the module's forms).

    Parameters
    ----------
    spec : dict
        The ``trajectory:`` block.
    scenario : Scenario
        The defaults of the linear form.
    duration_s : float, optional
        The linear form's duration [s] where the spec gives none (a sequence's dwell).
    base_dir : Path, optional
        The folder a ``file`` is relative to.

    Returns
    -------
    Trajectory

    Raises
    ------
    TrajectoryError
        One line naming the key or the file and what is wrong.
    """
    if not isinstance(spec, dict) or not spec:
        raise TrajectoryError(f"trajectory: must be a mapping (range_m, aspect_deg, target_altitude_m, ... or file), "
                              f"got {spec!r}")
    if "file" in spec:
        extra = sorted(set(spec) - {"file"})
        if extra:
            raise TrajectoryError(f"trajectory: file takes no other key, got {', '.join(extra)}")
        if not isinstance(spec["file"], str):
            raise TrajectoryError(f"trajectory file: must be a path, got {spec['file']!r}")
        path = Path(spec["file"])
        return read_trajectory_csv(path if path.is_absolute() or base_dir is None else Path(base_dir) / path)
    unknown = sorted(set(spec) - set(LINEAR_KEYS))
    if unknown:
        raise TrajectoryError(f"trajectory: unknown key {unknown[0]!r}; valid: {', '.join(LINEAR_KEYS + ('file',))}")
    sc = scenario
    given = {k: _pair(spec, k) for k in ("range_m", "aspect_deg", "target_altitude_m") if k in spec}
    dur = spec.get("duration_s", duration_s)
    if dur is None:
        raise TrajectoryError("trajectory: duration_s is needed (the time over which the values go from start to end)")
    dur = _number({"duration_s": dur}, "duration_s", 0.0)
    if dur < 0:
        raise TrajectoryError(f"trajectory duration_s must be >= 0, got {dur:g}")
    return Trajectory.linear(dur, range_m=given.get("range_m", sc.slant_range_m),
                             aspect_deg=given.get("aspect_deg"),  # omitted: the vertical missile's
                             target_altitude_m=given.get("target_altitude_m", sc.target_altitude_m),
                             observer_altitude_m=_number(spec, "observer_altitude_m", sc.observer_altitude_m),
                             los_azimuth_deg=_number(spec, "los_azimuth_deg", sc.los_azimuth_deg))


def load_trajectory(path, scenario: Scenario = DEFAULT, duration_s: float | None = None) -> Trajectory:
    """A trajectory from a YAML file holding a ``trajectory:`` block's content (or ``{trajectory: {...}}``).

    Parameters
    ----------
    path : str or Path
        The YAML file.
    scenario : Scenario
        The linear form's defaults.
    duration_s : float, optional
        The linear form's duration where the file gives none [s].

    Returns
    -------
    Trajectory
    """
    from mitsuba_ir.io.files import read_yaml  # lazy: io.files loads NumPy, the command line's --help does not

    p = Path(path)
    try:
        spec = read_yaml(p, "trajectory spec")
    except ValueError as exc:
        raise TrajectoryError(str(exc)) from None
    if isinstance(spec, dict) and set(spec) == {"trajectory"}:
        spec = spec["trajectory"]
    try:
        return trajectory_from_spec(spec, scenario, duration_s, p.parent)
    except TrajectoryError as exc:
        msg = str(exc)
        raise TrajectoryError(msg if str(p) in msg else f"trajectory spec {p}: {msg.removeprefix('trajectory: ')}") from None
