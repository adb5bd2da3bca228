"""The attitude conventions of DESIGN.md, each pinned."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seacam.errors import BadInputError
from seacam.geometry import Mount, body_attitude, body_attitude_deg, camera_attitude, camera_attitude_deg

ATOL = 1e-12
FORWARD, RIGHT, DOWN = np.eye(3)[2], np.eye(3)[0], np.eye(3)[1]  # camera axes


def test_convention_zero_attitude_looks_north_with_right_east():
    r = camera_attitude(0, 0, 0)
    assert np.allclose(r.apply(FORWARD), [1, 0, 0], atol=ATOL)
    assert np.allclose(r.apply(RIGHT), [0, 1, 0], atol=ATOL)
    assert np.allclose(r.apply(DOWN), [0, 0, 1], atol=ATOL)


def test_convention_yaw_is_clockwise_from_north():
    assert np.allclose(camera_attitude(90, 0, 0).apply(FORWARD), [0, 1, 0], atol=ATOL)


def test_convention_positive_pitch_looks_up_and_nadir_is_minus_90():
    assert camera_attitude(0, 10, 0).apply(FORWARD)[2] < 0
    assert np.allclose(camera_attitude(0, -90, 0).apply(FORWARD), [0, 0, 1], atol=ATOL)


def test_convention_positive_roll_puts_the_right_side_down():
    assert camera_attitude(0, 0, 10).apply(RIGHT)[2] > 0


def test_pitch_outside_range_names_the_field():
    with pytest.raises(BadInputError, match="pitch_deg"):
        camera_attitude(0, 91, 0)


angles = st.tuples(st.floats(0, 359.9), st.floats(-89, 89), st.floats(-179, 179))


@settings(max_examples=80, deadline=None)
@given(angles)
def test_camera_attitude_round_trips(ypr):
    yaw, pitch, roll = camera_attitude_deg(camera_attitude(*ypr))
    assert np.allclose([yaw, pitch, roll], ypr, atol=1e-8)


@settings(max_examples=80, deadline=None)
@given(angles)
def test_body_attitude_round_trips(rpy):
    roll, pitch, yaw = rpy[2], rpy[1], rpy[0]
    assert np.allclose(body_attitude_deg(body_attitude(roll, pitch, yaw)), [roll, pitch, yaw], atol=1e-8)


@settings(max_examples=80, deadline=None)
@given(body=angles, mount=angles)
def test_body_plus_mount_agrees_with_camera_attitude(body, mount):
    ned_from_body = body_attitude(body[2], body[1], body[0])
    m = Mount.from_angles_deg(*mount)
    combined = m.ned_from_camera(ned_from_body)
    rebuilt = camera_attitude(*camera_attitude_deg(combined))
    assert np.allclose(combined.as_matrix(), rebuilt.as_matrix(), atol=1e-9)


def test_zero_mount_on_a_level_body_is_the_body_heading():
    body = body_attitude(0, 0, 37.0)
    camera = Mount.from_angles_deg(0, 0, 0).ned_from_camera(body)
    assert np.allclose(camera_attitude_deg(camera), (37.0, 0.0, 0.0), atol=1e-9)


def test_nadir_mount_looks_down_and_image_right_is_body_right():
    body = body_attitude(0, 0, 0)
    camera = Mount.from_angles_deg(0, -90, 0).ned_from_camera(body)
    assert np.allclose(camera.apply(FORWARD), [0, 0, 1], atol=ATOL)
    assert np.allclose(camera.apply(RIGHT), [0, 1, 0], atol=ATOL)


def test_body_roll_right_wing_down_tilts_a_forward_camera_like_camera_roll():
    camera = Mount.from_angles_deg(0, 0, 0).ned_from_camera(body_attitude(5, 0, 0))
    assert np.allclose(camera_attitude_deg(camera), (0.0, 0.0, 5.0), atol=1e-9)


def test_lever_arm_rotates_with_the_body():
    m = Mount.from_angles_deg(0, -90, 0, lever_arm_m=(1.0, 0.0, 0.0))
    assert np.allclose(m.camera_offset_ned(body_attitude(0, 0, 90)), [0, 1, 0], atol=ATOL)
