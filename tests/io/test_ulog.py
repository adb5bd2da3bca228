"""Poses from a PX4 ULog: a small log written here byte by byte from the format's spec
(docs.px4.io "ULog File Format": header, flag bits, format, add-logged and data messages),
read back through pyulog, interpolated at a frame's time and checked against closed forms."""

import json
import struct
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from seacam.cli.main import main
from seacam.errors import BadInputError
from seacam.io.ulog import read_ulog_poses

MAGIC = b"ULog\x01\x12\x35"
FIELD_CODES = {"uint64_t": "Q", "double": "d", "float": "f", "uint16_t": "H", "uint8_t": "B"}


def message(kind: str, payload: bytes) -> bytes:
    """Every ULog message: uint16 size of the payload, uint8 type, payload."""
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def write_ulog(path: Path, topics: dict) -> Path:
    """``topics``: name -> (fields [(type, name, count)], rows [tuple of values])."""
    out = bytearray(MAGIC + b"\x01" + struct.pack("<Q", 0))  # version 1, start timestamp
    out += message("B", bytes(8) + bytes(8) + struct.pack("<3Q", 0, 0, 0))  # no flags, no appended data
    for name, (fields, _) in topics.items():
        spec = "".join(f"{t}[{n}] {f};" if n > 1 else f"{t} {f};" for t, f, n in fields)
        out += message("F", f"{name}:{spec}".encode())
    for msg_id, name in enumerate(topics):
        out += message("A", struct.pack("<BH", 0, msg_id) + name.encode())
    rows = [(row[0], msg_id, row) for msg_id, (_, (_, data)) in enumerate(topics.items()) for row in data]
    for _, msg_id, row in sorted(rows, key=lambda r: r[0]):  # in time order, as a logger writes
        fields = topics[list(topics)[msg_id]][0]
        code = "<" + "".join(f"{n}{FIELD_CODES[t]}" for t, _, n in fields)
        flat = [v for value in row for v in (value if isinstance(value, (tuple, list)) else (value,))]
        out += message("D", struct.pack("<H", msg_id) + struct.pack(code, *flat))
    path.write_bytes(bytes(out))
    return path


def wxyz(rotation: Rotation) -> tuple:
    x, y, z, w = rotation.as_quat()
    return (w, x, y, z)


POSITION_FIELDS = [("uint64_t", "timestamp", 1), ("double", "lat", 1), ("double", "lon", 1), ("float", "alt", 1)]
ATTITUDE_FIELDS = [("uint64_t", "timestamp", 1), ("float", "q", 4)]
GIMBAL_FIELDS = [("uint64_t", "timestamp", 1), ("float", "q", 4), ("uint16_t", "device_flags", 1)]
BODY_PITCH_DEG = 4.0


def flight(tmp_path: Path, gimbal_flags: int | None = None, extra: dict | None = None) -> Path:
    """Positions each second from 1 to 5 s (lat, lon, alt linear in time); a body turning at
    10 deg/s at a constant 4 deg nose-up pitch, sampled every 0.5 s from 0.5 to 5.5 s; a
    gimbal (if flags given) holding pitch -45 deg and yaw 30 deg."""
    position = [(int(t * 1e6), 63.0 + 1e-4 * t, 10.0 + 2e-4 * t, 100.0 + 5.0 * t) for t in np.arange(1.0, 5.5, 1.0)]
    attitude = [(int(t * 1e6), wxyz(Rotation.from_euler("ZYX", [10.0 * t, BODY_PITCH_DEG, 0.0], degrees=True)))
                for t in np.arange(0.5, 6.0, 0.5)]
    topics = {"vehicle_global_position": (POSITION_FIELDS, position), "vehicle_attitude": (ATTITUDE_FIELDS, attitude)}
    if gimbal_flags is not None:
        q = wxyz(Rotation.from_euler("ZYX", [30.0, -45.0, 0.0], degrees=True))
        topics["gimbal_device_attitude_status"] = (GIMBAL_FIELDS, [(int(t * 1e6), q, gimbal_flags) for t in np.arange(0.0, 7.0, 1.0)])
    return write_ulog(tmp_path / "flight.ulg", {**topics, **(extra or {})})


def test_pyulog_reads_the_hand_written_log(tmp_path):
    from pyulog import ULog

    log = ULog(str(flight(tmp_path)))
    names = {d.name for d in log.data_list}
    assert names == {"vehicle_global_position", "vehicle_attitude"}
    position = log.get_dataset("vehicle_global_position").data
    assert position["lat"][2] == 63.0 + 3e-4 and position["alt"][4] == np.float32(125.0)


def test_the_pose_at_a_frame_time_is_interpolated(tmp_path):
    """At 2.25 s: position linear between the 2 s and 3 s fixes; body yaw 22.5 deg (slerp
    between two attitudes differing only in yaw keeps the pitch), mount as given."""
    pose = read_ulog_poses(flight(tmp_path), mount_deg=(0.0, -90.0, 0.0)).at_time(2.25)
    assert (pose.lat_deg, pose.lon_deg, pose.alt_m) == pytest.approx((63.0 + 2.25e-4, 10.0 + 4.5e-4, 111.25), abs=1e-9)
    assert pose.frame == "body" and pose.mount_deg == (0.0, -90.0, 0.0)
    assert pose.attitude_deg == pytest.approx((0.0, BODY_PITCH_DEG, 22.5), abs=1e-5)  # float32 quaternions


def test_a_gimbal_in_the_vehicle_frame_turns_with_the_heading(tmp_path):
    """Yaw relative to the vehicle's heading, pitch to the horizon: at 2.25 s the camera looks
    30 deg right of the body's 22.5 deg heading, 45 deg down, whatever the body's pitch."""
    pose = read_ulog_poses(flight(tmp_path, gimbal_flags=0)).at_time(2.25)
    assert pose.frame == "camera"
    assert pose.attitude_deg == pytest.approx((0.0, -45.0, 52.5), abs=1e-5)


def test_a_yaw_locked_gimbal_keeps_its_heading(tmp_path):
    pose = read_ulog_poses(flight(tmp_path, gimbal_flags=16)).at_time(2.25)
    assert pose.attitude_deg == pytest.approx((0.0, -45.0, 30.0), abs=1e-5)


def test_times_outside_the_position_fixes_are_refused(tmp_path):
    table = read_ulog_poses(flight(tmp_path), mount_deg=(0.0, -90.0, 0.0))
    assert table.span_s == (1.0, 5.0)
    with pytest.raises(BadInputError, match="outside"):
        table.at_time(0.75)  # attitude known, position not yet: never extrapolated


def test_no_gimbal_and_no_mount_is_refused(tmp_path):
    with pytest.raises(BadInputError) as caught:
        read_ulog_poses(flight(tmp_path))
    assert caught.value.field == "--mount-deg"


def test_cli_project_from_a_ulog(tmp_path, capsys):
    """A nadir-mounted camera (mount pitch -90) on a body 4 deg nose up: the point straight
    below it appears f tan(4 deg) below the principal point, whatever the heading."""
    (tmp_path / "cam.toml").write_text('name = "p"\nwidth_px = 1280\nheight_px = 960\nfx_px = 1000.0\nfy_px = 1000.0\n'
                                       'cx_px = 640.0\ncy_px = 480.0\n')
    pose = read_ulog_poses(flight(tmp_path), mount_deg=(0.0, -90.0, 0.0)).at_time(3.0)
    code = main(["camera", "project", "--camera", str(tmp_path / "cam.toml"), "--ulog", str(tmp_path / "flight.ulg"),
                 "--time-s", "3", "--mount-deg", "0,-90,0", "--point", f"{pose.lat_deg!r},{pose.lon_deg!r},0",
                 "--refraction", "0", "--json"])
    record = json.loads(capsys.readouterr().out)[0]
    # nose up 4 deg swings the belly (the optical axis) forward: the foot lies aft, toward the bottom edge
    assert code == 0
    assert (record["u_px"], record["v_px"]) == pytest.approx((640.0, 480.0 + 1000.0 * np.tan(np.radians(BODY_PITCH_DEG))), abs=1e-3)


def test_a_file_that_is_not_a_ulog_exits_2_with_one_line(tmp_path, capsys):
    (tmp_path / "bad.ulg").write_bytes(b"not a log at all" * 10)
    code = main(["camera", "project", "--camera", "dji-fc350", "--ulog", str(tmp_path / "bad.ulg"), "--time-s", "1",
                 "--mount-deg", "0,-90,0", "--point", "63,10,0"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--ulog" in err


def test_mount_orientation_is_the_gimbal_when_no_device_status_is_logged(tmp_path):
    """PX4's mount_orientation (roll, pitch, yaw in radians), read like a vehicle-frame gimbal."""
    mount = ([("uint64_t", "timestamp", 1), ("float", "attitude_euler_angle", 3)],
             [(int(t * 1e6), (0.0, np.radians(-60.0), np.radians(-20.0))) for t in range(7)])
    pose = read_ulog_poses(flight(tmp_path, extra={"mount_orientation": mount})).at_time(2.25)
    assert pose.frame == "camera" and pose.attitude_deg == pytest.approx((0.0, -60.0, 2.5), abs=1e-5)


def test_samples_at_or_below_sea_level_are_left_out(tmp_path):
    position = [(int(t * 1e6), 63.0, 10.0, alt) for t, alt in ((1.0, -1.0), (2.0, 50.0), (3.0, 60.0))]
    attitude = [(int(t * 1e6), (1.0, 0.0, 0.0, 0.0)) for t in np.arange(1.0, 3.5, 0.5)]
    path = write_ulog(tmp_path / "deck.ulg", {"vehicle_global_position": (POSITION_FIELDS, position),
                                               "vehicle_attitude": (ATTITUDE_FIELDS, attitude)})
    table = read_ulog_poses(path, mount_deg=(0.0, -90.0, 0.0))
    assert table.span_s == (1.5, 3.0)  # 1.0 s is at -1 m; 1.5 s interpolates to 24.5 m
    assert table.at_time(1.5).alt_m == pytest.approx(24.5)


def test_a_cut_log_gives_one_line_and_nothing_on_stdout(tmp_path, capsys):
    data = flight(tmp_path).read_bytes()
    (tmp_path / "cut.ulg").write_bytes(data[:60])  # inside the definitions
    code = main(["camera", "project", "--camera", "dji-fc350", "--ulog", str(tmp_path / "cut.ulg"), "--time-s", "2",
                 "--mount-deg", "0,-90,0", "--point", "63,10,0"])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == "" and captured.err.count("\n") == 1
