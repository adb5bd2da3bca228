"""From a pose record (``seacam.io.poses``) to a posed ``Camera``, and the one place the
pose sources a command accepts (a pose table, a PX4 flight log, a photo's own metadata)
become a camera."""

from __future__ import annotations

from pathlib import Path

from seacam.errors import BadInputError
from seacam.geometry.camera import Camera
from seacam.geometry.cameras import CameraSpec
from seacam.geometry.earth import DEFAULT_REFRACTION
from seacam.geometry.orientation import Mount, body_attitude, camera_attitude
from seacam.io.exif import read_photo_pose
from seacam.io.poses import Pose, PoseTable, read_pose_table
from seacam.io.ulog import read_ulog_poses

__all__ = ["camera_from_pose", "pose_from_sources", "camera_from_sources"]


def camera_from_pose(spec: CameraSpec, pose: Pose, refraction: float = DEFAULT_REFRACTION) -> Camera:
    """The camera of one pose: a camera attitude (eq. 3.7) or a body attitude + mount.

    ``pose.alt_m`` is metres above mean sea level: the local frame's origin is at the sea.
    """
    roll, pitch, yaw = pose.attitude_deg
    if pose.frame == "camera":
        return Camera.from_pose(spec, pose.lat_deg, pose.lon_deg, pose.alt_m,
                                camera_attitude(yaw, pitch, roll), refraction)
    m_roll, m_pitch, m_yaw = pose.mount_deg
    mount = Mount.from_angles_deg(m_yaw, m_pitch, m_roll, pose.lever_arm_m)
    return Camera.from_body_pose(spec, pose.lat_deg, pose.lon_deg, pose.alt_m,
                                 body_attitude(roll, pitch, yaw), mount, refraction)


def pose_from_sources(
    poses: Path | None = None,
    frame: str | None = None,
    time_s: float | None = None,
    ulog: Path | None = None,
    mount_deg: tuple[float, float, float] | None = None,
    photo: Path | None = None,
) -> Pose:
    """The pose the command-line options ``--poses F.csv`` with ``--frame NAME`` or
    ``--time-s T``, ``--ulog F.ulg --time-s T [--mount-deg R,P,Y]``, or ``--photo F.jpg``
    describe; errors name the options."""
    given = [name for name, value in (("--poses", poses), ("--ulog", ulog), ("--photo", photo)) if value is not None]
    if len(given) != 1:
        raise BadInputError("--poses/--ulog/--photo", "give exactly one pose source"
                            + (f", got {' and '.join(given)}" if given else ""))
    if photo is not None:
        if frame is not None or time_s is not None or mount_deg is not None:
            raise BadInputError("--photo", "takes its pose from the photo: no --frame, --time-s or --mount-deg")
        return read_photo_pose(photo)
    if poses is not None:
        if mount_deg is not None:
            raise BadInputError("--mount-deg", "a pose table carries its own mount (frame = body columns)")
        table = read_pose_table(poses)
    else:
        if frame is not None:
            raise BadInputError("--frame", "a flight log is looked up by --time-s, not by frame name")
        table = read_ulog_poses(ulog, mount_deg)
    return _look_up(table, frame, time_s)


def _look_up(table: PoseTable, frame: str | None, time_s: float | None) -> Pose:
    if (frame is None) == (time_s is None):
        raise BadInputError("--frame/--time-s", "give exactly one of the two with a pose table")
    if frame is not None:
        return table.for_name(frame)
    try:
        return table.at_time(time_s)
    except BadInputError as error:
        raise BadInputError("--time-s", error.problem, error.where) from None


def camera_from_sources(spec: CameraSpec, refraction: float = DEFAULT_REFRACTION, **sources) -> Camera:
    """:func:`camera_from_pose` of :func:`pose_from_sources` (keyword arguments as there)."""
    return camera_from_pose(spec, pose_from_sources(**sources), refraction)
