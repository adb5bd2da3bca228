"""The per-frame pose table (DESIGN.md "Files users give and get"): where the camera was and
how it was turned, frame by frame, as numbers and angles.

CSV columns ``file, time_s, lat_deg, lon_deg, alt_m, roll_deg, pitch_deg, yaw_deg``:

- ``lat_deg``, ``lon_deg``: WGS84; ``alt_m``: metres above mean sea level (the sea surface
  the camera looks at), not above the ellipsoid;
- ``time_s``: seconds on any one clock shared by the table and the frames (empty where
  unknown: such a table is looked up by file name only);
- ``roll_deg, pitch_deg, yaw_deg``: the camera attitude (thesis eq. 3.7: yaw = heading of
  the optical axis clockwise from north, pitch = its elevation, positive up, roll about it),
  or, in a row whose ``frame`` column is ``body``, the aircraft's aerospace attitude in NED
  with the camera mount in ``mount_roll_deg, mount_pitch_deg, mount_yaw_deg`` (the camera
  attitude relative to the body axes) and an optional lever arm ``lever_x_m, lever_y_m,
  lever_z_m`` (camera centre in body axes).

This module is floor 1: it keeps numbers. ``seacam.geometry.poses`` turns a :class:`Pose`
into a ``Camera``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from seacam.errors import BadInputError
from seacam.io.tables import cell_number, read_csv_rows

__all__ = ["Pose", "PoseTable", "read_pose_table", "pose_table_csv", "POSE_COLUMNS"]

POSE_COLUMNS = ["file", "time_s", "lat_deg", "lon_deg", "alt_m", "roll_deg", "pitch_deg", "yaw_deg"]
_BODY_COLUMNS = ["mount_roll_deg", "mount_pitch_deg", "mount_yaw_deg"]
_LEVER_COLUMNS = ["lever_x_m", "lever_y_m", "lever_z_m"]

# Euler sequences whose scipy rotations differ from ``ned_from_camera`` (eq. 3.7) and
# ``ned_from_body`` (Rz Ry Rx) only by a constant factor on the left, so that slerp between
# them is slerp between the attitudes themselves (tested against seacam.geometry).
_CAMERA_SEQUENCE = "YXZ"  # angles (yaw, pitch, roll)
_BODY_SEQUENCE = "ZYX"  # angles (yaw, pitch, roll)


@dataclass(frozen=True)
class Pose:
    """One frame's pose.

    ``attitude_deg`` is (roll, pitch, yaw) in degrees: the camera attitude (eq. 3.7) when
    ``frame == "camera"``, the body attitude in NED when ``frame == "body"``; then
    ``mount_deg`` (roll, pitch, yaw of the camera relative to the body) and
    ``lever_arm_m`` (body axes, metres) say where the camera sits. ``alt_m`` is metres above
    mean sea level; ``time_s`` None where unknown.
    """

    name: str
    time_s: float | None
    lat_deg: float
    lon_deg: float
    alt_m: float
    attitude_deg: tuple[float, float, float]
    frame: str = "camera"
    mount_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    lever_arm_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if self.frame not in ("camera", "body"):
            raise BadInputError("frame", f"must be 'camera' or 'body', got {self.frame!r}")
        _check_position(self.lat_deg, self.lon_deg, self.alt_m, self.name or "pose")
        for field_name, triple in (("attitude_deg", self.attitude_deg), ("mount_deg", self.mount_deg)):
            if not -90.0 <= triple[1] <= 90.0:
                raise BadInputError("pitch_deg" if field_name == "attitude_deg" else "mount_pitch_deg",
                                    f"must be in [-90, 90], got {triple[1]!r}", self.name or None)


def _check_position(lat_deg: float, lon_deg: float, alt_m: float, where: str) -> None:
    if not -90.0 <= lat_deg <= 90.0:
        raise BadInputError("lat_deg", f"must be in [-90, 90], got {lat_deg!r}", where)
    if not -180.0 <= lon_deg <= 360.0:
        raise BadInputError("lon_deg", f"must be in [-180, 360], got {lon_deg!r}", where)
    if not alt_m > 0.0:
        raise BadInputError("alt_m", f"must be above the sea (> 0 m above mean sea level), got {alt_m!r}", where)


@dataclass(frozen=True)
class PoseTable:
    """Poses of many frames, looked up by file name or interpolated in time.

    ``poses`` are kept in the given order; :meth:`at_time` needs every pose to have a time,
    strictly increasing, and one ``frame`` kind for the whole table.
    """

    poses: tuple[Pose, ...]
    source: str = "poses"
    _time_s: np.ndarray = field(init=False, repr=False, compare=False)
    _time_problem: tuple[str, str] | None = field(init=False, repr=False, compare=False)
    _by_name: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not self.poses:
            raise BadInputError(self.source, "the pose table has no rows")
        object.__setattr__(self, "poses", tuple(self.poses))
        object.__setattr__(self, "_time_s", np.array([np.nan if p.time_s is None else p.time_s for p in self.poses]))
        object.__setattr__(self, "_time_problem", self._check_times())
        names = [p.name for p in self.poses if p.name]
        if len(set(names)) != len(names):
            twice = next(n for n in names if names.count(n) > 1)
            raise BadInputError("file", f"{twice!r} appears more than once", self.source)
        # row index by name and by file name, the first row winning (a per-frame lookup in a
        # long table must not scan it: the thermal pipeline asks once a frame and object)
        by_name: dict[str, int] = {}
        for index, pose in enumerate(self.poses):
            if pose.name:
                by_name.setdefault(pose.name, index)
                by_name.setdefault(Path(pose.name).name, index)
        object.__setattr__(self, "_by_name", by_name)

    def __len__(self) -> int:
        return len(self.poses)

    @property
    def span_s(self) -> tuple[float, float]:
        """(first, last) time of the table, seconds."""
        times = self._times()
        return float(times[0]), float(times[-1])

    def for_name(self, name: str) -> Pose:
        """The pose of the frame called ``name`` (a file name or its path)."""
        hits = [self._by_name[key] for key in (str(name), Path(str(name)).name) if key in self._by_name]
        if hits:
            return self.poses[min(hits)]
        raise BadInputError("file", f"frame {name!r} is not in the pose table", self.source)

    def at_time(self, time_s: float, name: str = "") -> Pose:
        """The pose at ``time_s``: position linear in time, attitudes (and mount) by slerp.

        A time outside the table's span is refused, never extrapolated.
        """
        times = self._times()
        t = float(time_s)
        if not (math.isfinite(t) and times[0] <= t <= times[-1]):
            raise BadInputError("time_s", f"{time_s!r} s is outside the pose table's span "
                                f"[{times[0]:.6f}, {times[-1]:.6f}] s", self.source)
        hit = np.flatnonzero(times == t)
        if len(hit):  # a sample's own time: its pose as it stands
            return replace(self.poses[hit[0]], name=name or self.poses[hit[0]].name)
        i = int(np.searchsorted(times, t, side="right") - 1)
        a, b = self.poses[i], self.poses[i + 1]
        w = (t - times[i]) / (times[i + 1] - times[i])
        sequence = _CAMERA_SEQUENCE if a.frame == "camera" else _BODY_SEQUENCE

        def mix(x, y) -> tuple[float, ...]:
            return tuple(float(v) for v in (1.0 - w) * np.asarray(x, float) + w * np.asarray(y, float))

        lat, lon, alt = mix((a.lat_deg, a.lon_deg, a.alt_m), (b.lat_deg, b.lon_deg, b.alt_m))
        return Pose(name, t, lat, lon, alt, _slerp_deg(a.attitude_deg, b.attitude_deg, w, sequence), a.frame,
                    _slerp_deg(a.mount_deg, b.mount_deg, w, _CAMERA_SEQUENCE), mix(a.lever_arm_m, b.lever_arm_m))

    def for_frame(self, name: str, time_s: float | None = None, time_offset_s: float = 0.0) -> Pose:
        """The pose of a frame (``seacam.io.frames.Frame``'s name and time): the row of its
        name where the table has one, else the pose at ``time_s + time_offset_s`` (the
        offset takes a video's clock, which starts at 0, to the table's)."""
        if self._by_name:
            try:
                return self.for_name(name)
            except BadInputError:
                if time_s is None:
                    raise
        if time_s is None:
            raise BadInputError("file", f"frame {name!r} has no time and the pose table no names", self.source)
        return self.at_time(float(time_s) + float(time_offset_s), name=name)

    def _times(self) -> np.ndarray:
        if self._time_problem is not None:
            raise BadInputError(self._time_problem[0], self._time_problem[1], self.source)
        return self._time_s

    def _check_times(self) -> tuple[str, str] | None:
        """Why the table cannot be interpolated in time (field, problem), or None."""
        times = self._time_s
        if not np.isfinite(times).all():
            row = int(np.flatnonzero(~np.isfinite(times))[0])
            return "time_s", f"pose {row + 1} ({self.poses[row].name or 'unnamed'}) has no time"
        if len(times) > 1 and not (np.diff(times) > 0).all():
            row = int(np.flatnonzero(~(np.diff(times) > 0))[0]) + 1
            return "time_s", f"times must increase strictly, pose {row + 1} is at {times[row]!r} s after {times[row - 1]!r} s"
        if len({p.frame for p in self.poses}) > 1:
            return "frame", "a table interpolated in time needs one frame kind (all camera or all body)"
        return None


def _slerp_deg(a_deg, b_deg, weight: float, sequence: str) -> tuple[float, float, float]:
    """(roll, pitch, yaw) a fraction ``weight`` of the way from ``a_deg`` to ``b_deg``."""
    if tuple(a_deg) == tuple(b_deg):
        return tuple(float(x) for x in a_deg)
    ends = Rotation.from_euler(sequence, [[a[2], a[1], a[0]] for a in (a_deg, b_deg)], degrees=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock at nadir: same rotation
        yaw, pitch, roll = Slerp([0.0, 1.0], ends)([weight])[0].as_euler(sequence, degrees=True)
    return float(roll), float(pitch), float(yaw % 360.0)


def read_pose_table(path: Path) -> PoseTable:
    """The pose table of a CSV file; errors name the file, line and column."""
    path = Path(path)
    rows = read_csv_rows(path, POSE_COLUMNS[2:], text=("file", "time_s"),
                         optional=("frame", *_BODY_COLUMNS, *_LEVER_COLUMNS))
    poses = []
    for line, row in enumerate(rows, start=2):
        where = f"{path}:{line}"
        frame = row["frame"].lower() or "camera"
        if frame not in ("camera", "body"):
            raise BadInputError("frame", f"must be 'camera' or 'body', got {row['frame']!r}", where)
        mount = (0.0, 0.0, 0.0)
        lever = (0.0, 0.0, 0.0)
        if frame == "body":
            mount = tuple(_number(row, c, where, required=True) for c in _BODY_COLUMNS)
            lever = tuple(_number(row, c, where, required=False) or 0.0 for c in _LEVER_COLUMNS)
        else:
            for column in (*_BODY_COLUMNS, *_LEVER_COLUMNS):
                if row[column] and _number(row, column, where, required=False) != 0.0:
                    raise BadInputError(column, "a mount goes with frame = body, not a camera attitude", where)
        attitude = (row["roll_deg"], row["pitch_deg"], row["yaw_deg"])
        try:
            poses.append(Pose(row["file"], _number(row, "time_s", where, required=False), row["lat_deg"],
                              row["lon_deg"], row["alt_m"], attitude, frame, mount, lever))
        except BadInputError as error:
            raise BadInputError(error.field, error.problem, where) from None
    return PoseTable(tuple(poses), str(path))


def _number(row: dict, column: str, where: str, required: bool) -> float | None:
    text = row[column]
    if not text:
        if required:
            raise BadInputError(column, "missing value", where)
        return None
    return cell_number(column, text, where)


def pose_table_csv(table: PoseTable) -> tuple[list[str], list[list]]:
    """Header and rows of ``table`` in the CSV form :func:`read_pose_table` reads."""
    body = any(p.frame == "body" for p in table.poses)
    header = POSE_COLUMNS + (["frame", *_BODY_COLUMNS, *_LEVER_COLUMNS] if body else [])
    rows = []
    for p in table.poses:
        row = [p.name, "" if p.time_s is None else p.time_s, p.lat_deg, p.lon_deg, p.alt_m, *p.attitude_deg]
        if body:
            row += [p.frame, *p.mount_deg, *p.lever_arm_m]
        rows.append(row)
    return header, rows
