"""Camera attitude (thesis eq. 3.7), aircraft body attitude, and the camera mount.

All three give ``scipy.spatial.transform.Rotation`` objects named ``dst_from_src``:
``ned_from_camera.apply(v_camera)`` is the same vector in north-east-down.

Camera attitude: yaw = heading of the optical axis, clockwise from north; pitch =
elevation of the optical axis, positive up (nadir is -90 deg); roll = rotation about the
optical axis, positive when the image's right side goes down. Eq. 3.7,
``wRc = Ry(yaw) Rx(pitch) Rz(roll)``, is written in the thesis's world frame (x east,
y down, z north), which coincides with the camera frame at zero attitude
(:func:`w_from_ned`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from seacam.validate import finite, in_range, points_array

__all__ = [
    "NED_FROM_ZERO_CAMERA",
    "w_from_ned",
    "camera_attitude",
    "camera_attitude_deg",
    "body_attitude",
    "body_attitude_deg",
    "Mount",
]

# Camera (x right, y down, z forward) at zero attitude: forward = north, right = east,
# down = down. The same matrix maps a zero-mounted camera into body axes (x fwd, y right,
# z down).
NED_FROM_ZERO_CAMERA = Rotation.from_matrix([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def w_from_ned(vectors_ned: np.ndarray) -> np.ndarray:
    """NED vectors (..., 3) -> the thesis's world frame w (east, down, north), eq. 3.7."""
    d = np.asarray(vectors_ned, dtype=np.float64)
    return np.stack([d[..., 1], d[..., 2], d[..., 0]], axis=-1)


def camera_attitude(yaw_deg: float, pitch_deg: float, roll_deg: float) -> Rotation:
    """``ned_from_camera`` for a camera attitude (eq. 3.7)."""
    yaw = finite("yaw_deg", yaw_deg)
    pitch = in_range("pitch_deg", pitch_deg, -90.0, 90.0)
    roll = finite("roll_deg", roll_deg)
    return NED_FROM_ZERO_CAMERA * Rotation.from_euler("YXZ", [yaw, pitch, roll], degrees=True)


def camera_attitude_deg(ned_from_camera: Rotation) -> tuple[float, float, float]:
    """(yaw_deg, pitch_deg, roll_deg) of a ``ned_from_camera`` rotation; yaw in [0, 360).

    At pitch = +-90 deg yaw and roll turn about the same axis; roll is then reported 0.
    """
    relative = NED_FROM_ZERO_CAMERA.inv() * ned_from_camera
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock at nadir is expected
        yaw, pitch, roll = relative.as_euler("YXZ", degrees=True)
    return _heading_deg(yaw), float(pitch), float(roll)


def body_attitude(roll_deg: float, pitch_deg: float, yaw_deg: float) -> Rotation:
    """``ned_from_body`` for aerospace angles: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    roll = finite("roll_deg", roll_deg)
    pitch = in_range("pitch_deg", pitch_deg, -90.0, 90.0)
    yaw = finite("yaw_deg", yaw_deg)
    return Rotation.from_euler("ZYX", [yaw, pitch, roll], degrees=True)


def body_attitude_deg(ned_from_body: Rotation) -> tuple[float, float, float]:
    """(roll_deg, pitch_deg, yaw_deg) of a ``ned_from_body`` rotation; yaw in [0, 360)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        yaw, pitch, roll = ned_from_body.as_euler("ZYX", degrees=True)
    return float(roll), float(pitch), _heading_deg(yaw)


def _heading_deg(angle_deg: float) -> float:
    """An angle in [0, 360): a tiny negative angle wraps to 0, not to 360.0."""
    heading = float(angle_deg) % 360.0
    return 0.0 if heading >= 360.0 - 1e-9 else heading


@dataclass(frozen=True)
class Mount:
    """A camera fixed in an aircraft: its attitude relative to the body axes and lever arm.

    ``body_from_camera`` follows the camera-attitude convention with the body axes in
    place of north-east-down: zero looks along body x with image right = body y; a nadir
    camera has pitch -90 deg. ``lever_arm_m`` is the camera centre in body axes, metres.
    """

    body_from_camera: Rotation
    lever_arm_m: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        arm = points_array("lever_arm_m", self.lever_arm_m, 3)
        if arm.shape[0] != 1 or not np.isfinite(arm).all():
            from seacam.errors import BadInputError

            raise BadInputError("lever_arm_m", f"must be 3 finite numbers, got {self.lever_arm_m!r}")
        object.__setattr__(self, "lever_arm_m", arm[0])

    @classmethod
    def from_angles_deg(
        cls, yaw_deg: float, pitch_deg: float, roll_deg: float, lever_arm_m=(0.0, 0.0, 0.0)
    ) -> "Mount":
        """Mount from its yaw/pitch/roll relative to the body (camera convention)."""
        return cls(camera_attitude(yaw_deg, pitch_deg, roll_deg), np.asarray(lever_arm_m, float))

    def angles_deg(self) -> tuple[float, float, float]:
        """(yaw_deg, pitch_deg, roll_deg) of the mount relative to the body."""
        return camera_attitude_deg(self.body_from_camera)

    def ned_from_camera(self, ned_from_body: Rotation) -> Rotation:
        """The camera attitude given the body's."""
        return ned_from_body * self.body_from_camera

    def camera_offset_ned(self, ned_from_body: Rotation) -> np.ndarray:
        """Camera centre minus body origin, in NED metres, shape (3,)."""
        return ned_from_body.apply(self.lever_arm_m)


def heading_rad(vectors_ned: np.ndarray) -> np.ndarray:
    """Heading clockwise from north of NED vectors (N, 3), radians in [0, 2 pi)."""
    vectors_ned = points_array("vectors_ned", vectors_ned, 3)
    return np.mod(np.arctan2(vectors_ned[:, 1], vectors_ned[:, 0]), 2.0 * math.pi)
