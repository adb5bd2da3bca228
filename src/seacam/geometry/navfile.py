"""Reader for per-photo navigation files of the tek5030 lab-camera-pose format (the
Holmenkollen data set): 20 numbers, one per line.

fu fv s cu cv (intrinsics, px); k1 k2 k3 (radial distortion, OpenCV order k1 k2 0 0 k3);
the camera's position in the body frame (x y z, m); the camera->body rotation as roll
pitch yaw (rad) with R = Rz(yaw) Ry(pitch) Rx(roll) mapping the optical frame (x right,
y down, z forward) into the body frame — this is ``body_from_camera`` directly, not
seacam's mount angles; the body's latitude, longitude (deg) and height (m); the body
attitude in NED as roll pitch yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from seacam.errors import BadInputError
from seacam.geometry.camera import Camera
from seacam.geometry.cameras import CameraSpec
from seacam.geometry.intrinsics import Distortion, Intrinsics
from seacam.geometry.orientation import Mount

__all__ = ["read_tek5030_camera"]


def read_tek5030_camera(path: Path, width_px: int, height_px: int, refraction: float = 0.0) -> Camera:
    """The posed camera of one photo's navigation file."""
    path = Path(path)
    try:
        values = [float(x) for x in path.read_text().split()]
    except (OSError, ValueError) as error:
        raise BadInputError(str(path), f"not a navigation file ({error})") from None
    if len(values) != 20:
        raise BadInputError(str(path), f"expected 20 numbers, got {len(values)}")
    fu, fv, skew, cu, cv, k1, k2, k3 = values[:8]
    lever_arm, mount_rpy = values[8:11], values[11:14]
    lat, lon, height = values[14:17]
    body_rpy = values[17:20]
    spec = CameraSpec(
        name=path.stem,
        intrinsics=Intrinsics(fu, fv, cu, cv, width_px, height_px, skew),
        distortion=Distortion(k1, k2, 0.0, 0.0, k3),
        source=str(path),
    )
    mount = Mount(Rotation.from_euler("ZYX", mount_rpy[::-1]), np.array(lever_arm))
    ned_from_body = Rotation.from_euler("ZYX", body_rpy[::-1])
    return Camera.from_body_pose(spec, lat, lon, height, ned_from_body, mount, refraction)
