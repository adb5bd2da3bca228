"""Poses from a PX4 flight log (ULog, read with pyulog).

Topics used:

- ``vehicle_global_position``: ``lat``, ``lon`` (degrees) and ``alt`` (metres above mean
  sea level, PX4's AMSL altitude; not ``alt_ellipsoid``);
- ``vehicle_attitude``: ``q[0..3]``, the body attitude in NED as a Hamilton quaternion
  (w, x, y, z), body axes forward-right-down;
- the gimbal, if logged: ``gimbal_device_attitude_status`` (quaternion ``q``, with
  ``device_flags``) or else ``mount_orientation`` (``attitude_euler_angle``, radians,
  roll-pitch-yaw). A stabilised gimbal holds roll and pitch to the horizon: its attitude is
  taken in the vehicle-heading frame (NED turned by the body's yaw), or in NED itself
  when the yaw-lock / yaw-in-earth-frame flag (16 / 64) is set.

The table has one row per attitude sample inside the span of the position (and gimbal)
samples, positions interpolated linearly to it; times are the log's, seconds since boot.
With a gimbal the rows give the camera attitude (the gimbal's x axis is the optical axis,
its y axis image right); without one, or when ``mount_deg`` is given, they give the
body attitude and that fixed mount. Samples at or below sea level are left out.
"""

from __future__ import annotations

import contextlib
import io
import struct
import warnings
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from seacam.errors import BadInputError
from seacam.io.poses import Pose, PoseTable

__all__ = ["read_ulog_poses"]

_TOPICS = ["vehicle_global_position", "vehicle_attitude", "gimbal_device_attitude_status", "mount_orientation"]
_YAW_IN_EARTH_FRAME = 16 | 64  # GIMBAL_DEVICE_FLAGS_YAW_LOCK | ..._YAW_IN_EARTH_FRAME


def read_ulog_poses(path: Path, mount_deg: tuple[float, float, float] | None = None,
                    option: str = "--ulog") -> PoseTable:
    """The pose table of a ULog file.

    Parameters
    ----------
    path : Path
        The ``.ulg`` file.
    mount_deg : (roll, pitch, yaw) degrees, optional
        The camera's fixed mount relative to the body (camera-attitude convention); needed
        when the log has no gimbal, and used instead of a logged gimbal when given.
    """
    from pyulog import ULog
    from pyulog.core import ULogException

    path = Path(path)
    if not path.is_file():
        raise BadInputError(option, "file not found", str(path))
    try:
        # pyulog prints its complaints about damaged files: keep them off the one-line error
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            log = ULog(str(path), _TOPICS)
    except (ULogException, OSError, struct.error, ValueError, IndexError, KeyError, UnicodeDecodeError) as error:
        raise BadInputError(option, f"not a readable ULog file ({type(error).__name__}: {error})", str(path)) from None
    topics = {d.name: d.data for d in log.data_list if d.multi_id == 0}
    for name in ("vehicle_global_position", "vehicle_attitude"):
        if name not in topics or len(topics[name]["timestamp"]) == 0:
            raise BadInputError(option, f"the log has no {name} messages", str(path))
    position, attitude = topics["vehicle_global_position"], topics["vehicle_attitude"]
    t_position = position["timestamp"] * 1e-6
    t = attitude["timestamp"] * 1e-6
    ned_from_body = _quaternions(attitude, "q")
    gimbal = None if mount_deg is not None else _gimbal(topics)
    if gimbal is None and mount_deg is None:
        raise BadInputError("--mount-deg", "the log has no gimbal attitude: give the camera mount", str(path))
    low, high = t_position[0], t_position[-1]
    if gimbal is not None:
        low, high = max(low, gimbal[0][0]), min(high, gimbal[0][-1])
    keep = (t >= low) & (t <= high) & np.concatenate([[True], np.diff(t) > 0])
    if not keep.any():
        raise BadInputError(option, "no attitude sample falls inside the span of the position samples", str(path))
    t, ned_from_body = t[keep], ned_from_body[keep]
    lat, lon, alt = (np.interp(t, t_position, np.asarray(position[k], float)) for k in ("lat", "lon", "alt"))
    body_angles = _angles_deg(ned_from_body)
    if gimbal is None:
        frame, mount = "body", tuple(float(x) for x in mount_deg)
        angles = body_angles
    else:
        times, ned_from_gimbal_raw, earth = gimbal
        turned = Slerp(times, ned_from_gimbal_raw)(t)
        heading = Rotation.from_euler("Z", body_angles[:, 2:3], degrees=True)
        in_earth = earth[np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)]
        ned_from_gimbal = Rotation.from_quat(np.where(in_earth[:, None], turned.as_quat(), (heading * turned).as_quat()))
        frame, mount = "camera", (0.0, 0.0, 0.0)
        angles = _angles_deg(ned_from_gimbal)
    poses = tuple(Pose("", float(t[i]), float(lat[i]), float(lon[i]), float(alt[i]), tuple(angles[i]), frame, mount)
                  for i in range(len(t)) if np.isfinite([lat[i], lon[i], alt[i]]).all() and alt[i] > 0.0)
    if not poses:
        raise BadInputError(option, "no position sample above sea level", str(path))
    return PoseTable(poses, str(path))


def _quaternions(data: dict, field: str) -> Rotation:
    """PX4's Hamilton (w, x, y, z) quaternions -> Rotation (scipy wants x, y, z, w)."""
    wxyz = np.column_stack([np.asarray(data[f"{field}[{i}]"], float) for i in range(4)])
    norms = np.linalg.norm(wxyz, axis=1)
    if not (np.isfinite(wxyz).all() and (norms > 0.5).all()):
        raise BadInputError("--ulog", f"{field}: quaternions must be finite and of unit length")
    return Rotation.from_quat(wxyz[:, [1, 2, 3, 0]])


def _gimbal(topics: dict):
    """(times_s, attitude Rotation, yaw-in-earth-frame flags) of the logged gimbal, or None."""
    status = topics.get("gimbal_device_attitude_status")
    if status is not None and len(status["timestamp"]) >= 2:
        flags = np.asarray(status.get("device_flags", np.zeros(len(status["timestamp"]))), int)
        return _strictly_increasing(status["timestamp"] * 1e-6, _quaternions(status, "q"),
                                    (flags & _YAW_IN_EARTH_FRAME) != 0)
    orientation = topics.get("mount_orientation")
    if orientation is not None and len(orientation["timestamp"]) >= 2:
        rpy = np.column_stack([orientation[f"attitude_euler_angle[{i}]"] for i in range(3)])
        rotation = Rotation.from_euler("ZYX", rpy[:, ::-1])
        return _strictly_increasing(orientation["timestamp"] * 1e-6, rotation, np.zeros(len(rpy), bool))
    return None


def _strictly_increasing(times: np.ndarray, rotation: Rotation, flags: np.ndarray):
    keep = np.concatenate([[True], np.diff(times) > 0])
    return times[keep], rotation[keep], flags[keep]


def _angles_deg(ned_from_frame: Rotation) -> np.ndarray:
    """(roll, pitch, yaw) degrees, shape (N, 3), of frames whose x axis looks forward and y
    right: aerospace angles of a body, and the camera-attitude angles (eq. 3.7) of a camera
    looking along x with image right along y."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        yaw, pitch, roll = ned_from_frame.as_euler("ZYX", degrees=True).T
    return np.column_stack([roll, pitch, np.mod(yaw, 360.0)])
