"""The pose table: reading (camera and body+mount forms, BOM, bad files), lookup by name,
interpolation in time against closed forms."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from seacam.cli.main import main
from seacam.errors import BadInputError
from seacam.geometry.orientation import body_attitude, camera_attitude
from seacam.io.poses import Pose, PoseTable, pose_table_csv, read_pose_table
from seacam.io.tables import csv_text

HEADER = "file,time_s,lat_deg,lon_deg,alt_m,roll_deg,pitch_deg,yaw_deg"
ATOL_DEG = 1e-9


def write(path: Path, text: str, encoding: str = "utf-8") -> Path:
    path.write_bytes(text.encode(encoding))
    return path


def camera_table(tmp_path) -> PoseTable:
    return read_pose_table(write(tmp_path / "p.csv", HEADER + "\n"
                                 "a.jpg,10,63.0,10.0,100,0,-30,10\n"
                                 "b.jpg,20,63.002,10.004,140,0,-30,50\n"))


def test_camera_rows_are_read_with_their_numbers(tmp_path):
    table = camera_table(tmp_path)
    pose = table.for_name("b.jpg")
    assert (pose.time_s, pose.lat_deg, pose.lon_deg, pose.alt_m) == (20.0, 63.002, 10.004, 140.0)
    assert pose.attitude_deg == (0.0, -30.0, 50.0) and pose.frame == "camera"
    assert table.for_name("/some/folder/a.jpg").name == "a.jpg"  # a path finds its file name


def test_body_rows_carry_their_mount_and_lever_arm(tmp_path):
    path = write(tmp_path / "p.csv", HEADER + ",frame,mount_roll_deg,mount_pitch_deg,mount_yaw_deg,lever_x_m,lever_y_m,lever_z_m\n"
                 "a.jpg,1,63,10,100,2,3,40,body,0,-90,0,0.5,0,0.1\n")
    pose = read_pose_table(path).for_name("a.jpg")
    assert pose.frame == "body" and pose.mount_deg == (0.0, -90.0, 0.0) and pose.lever_arm_m == (0.5, 0.0, 0.1)


def test_a_table_written_reads_back_the_same(tmp_path):
    table = camera_table(tmp_path)
    header, rows = pose_table_csv(table)
    again = read_pose_table(write(tmp_path / "again.csv", csv_text(header, rows)))
    assert again.poses == table.poses


def test_a_byte_order_mark_is_accepted(tmp_path):
    path = write(tmp_path / "bom.csv", "\ufeff" + HEADER + "\na.jpg,1,63,10,100,0,-30,10\n")
    assert read_pose_table(path).for_name("a.jpg").lat_deg == 63.0


def test_a_file_not_in_utf8_is_refused_with_one_line(tmp_path, capsys):
    path = write(tmp_path / "latin.csv", HEADER + "\nbild_\u00fc.jpg,1,63,10,100,0,-30,10\n", "latin-1")
    code = main(["camera", "project", "--camera", "dji-fc350", "--poses", str(path), "--frame", "x.jpg",
                 "--point", "63,10,0"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "not UTF-8" in err and "latin.csv" in err


@pytest.mark.parametrize("row, field, line", [
    ("a.jpg,1,63,10,100,0,-30,ten", "yaw_deg", 2),
    ("a.jpg,1,63,10,-5,0,-30,10", "alt_m", 2),
    ("a.jpg,1,95,10,100,0,-30,10", "lat_deg", 2),
    ("a.jpg,1,63,10,100,0,-120,10", "pitch_deg", 2),
    ("a.jpg,x,63,10,100,0,-30,10", "time_s", 2),
])
def test_bad_cells_name_file_line_and_column(tmp_path, row, field, line):
    path = write(tmp_path / "bad.csv", HEADER + "\n" + row + "\n")
    with pytest.raises(BadInputError) as caught:
        read_pose_table(path)
    assert caught.value.field == field and caught.value.where == f"{path}:{line}"


def test_a_body_row_without_its_mount_is_refused(tmp_path):
    path = write(tmp_path / "p.csv", HEADER + ",frame,mount_roll_deg,mount_pitch_deg,mount_yaw_deg\n"
                 "a.jpg,1,63,10,100,0,0,0,camera,,,\nb.jpg,2,63,10,100,0,0,0,body,0,,0\n")
    with pytest.raises(BadInputError) as caught:
        read_pose_table(path)
    assert caught.value.field == "mount_pitch_deg" and caught.value.where.endswith(":3")


def test_a_missing_column_is_named(tmp_path):
    with pytest.raises(BadInputError) as caught:
        read_pose_table(write(tmp_path / "p.csv", "file,time_s,lat_deg,lon_deg,alt_m,roll_deg,pitch_deg\n"))
    assert caught.value.field == "yaw_deg"


def test_position_is_linear_in_time(tmp_path):
    pose = camera_table(tmp_path).at_time(12.5)
    assert pose.lat_deg == pytest.approx(63.0005, abs=1e-12)
    assert pose.lon_deg == pytest.approx(10.001, abs=1e-12)
    assert pose.alt_m == pytest.approx(110.0, abs=1e-12)


def test_a_turn_at_constant_elevation_interpolates_the_heading(tmp_path):
    """Two camera attitudes differing only in yaw: the slerp between them turns the optical
    axis about the vertical at constant elevation, so the heading moves linearly."""
    roll, pitch, yaw = camera_table(tmp_path).at_time(12.5).attitude_deg
    assert (roll, pitch, yaw) == pytest.approx((0.0, -30.0, 20.0), abs=ATOL_DEG)


def test_heading_interpolates_across_north():
    table = PoseTable((Pose("a", 0.0, 63, 10, 100, (0, -20, 350)), Pose("b", 1.0, 63, 10, 100, (0, -20, 10))))
    _, pitch, yaw = table.at_time(0.5).attitude_deg
    assert min(yaw, 360 - yaw) == pytest.approx(0.0, abs=ATOL_DEG) and pitch == pytest.approx(-20.0)


@pytest.mark.parametrize("frame", ["camera", "body"])
def test_slerp_is_the_geodesic_between_the_attitudes(frame, rng):
    """At a fraction w of the time, the attitude lies on the shortest rotation from the first
    to the second: w of the total angle from the first, 1 - w from the second."""
    build = (lambda r, p, y: camera_attitude(y, p, r)) if frame == "camera" else body_attitude
    for _ in range(20):
        a = (rng.uniform(-60, 60), rng.uniform(-80, 80), rng.uniform(0, 360))
        b = (rng.uniform(-60, 60), rng.uniform(-80, 80), rng.uniform(0, 360))
        mount = (0.0, -90.0, 0.0) if frame == "body" else (0.0, 0.0, 0.0)
        table = PoseTable((Pose("a", 0.0, 63, 10, 100, a, frame, mount), Pose("b", 4.0, 63, 10, 100, b, frame, mount)))
        w = rng.uniform(0.05, 0.95)
        mid = build(*table.at_time(4.0 * w).attitude_deg)
        ra, rb = build(*a), build(*b)
        total = (ra.inv() * rb).magnitude()
        assert (ra.inv() * mid).magnitude() == pytest.approx(w * total, abs=1e-9)
        assert (mid.inv() * rb).magnitude() == pytest.approx((1 - w) * total, abs=1e-9)


def test_a_time_outside_the_span_is_refused(tmp_path):
    table = camera_table(tmp_path)
    for t in (9.999, 20.001, float("nan")):
        with pytest.raises(BadInputError) as caught:
            table.at_time(t)
        assert caught.value.field == "time_s" and "outside" in caught.value.problem
    assert table.at_time(20.0).attitude_deg == (0.0, -30.0, 50.0)  # the ends are inside


def test_a_frame_not_in_the_table_is_refused(tmp_path):
    with pytest.raises(BadInputError, match="not in the pose table"):
        camera_table(tmp_path).for_name("c.jpg")


def test_times_must_increase_and_be_known(tmp_path):
    unordered = write(tmp_path / "u.csv", HEADER + "\na.jpg,2,63,10,100,0,-30,10\nb.jpg,1,63,10,100,0,-30,10\n")
    with pytest.raises(BadInputError, match="increase"):
        read_pose_table(unordered).at_time(1.5)
    untimed = read_pose_table(write(tmp_path / "n.csv", HEADER + "\na.jpg,,63,10,100,0,-30,10\n"))
    assert untimed.for_name("a.jpg").time_s is None
    with pytest.raises(BadInputError, match="no time"):
        untimed.at_time(0.0)


def test_a_file_named_twice_is_refused(tmp_path):
    with pytest.raises(BadInputError, match="more than once"):
        read_pose_table(write(tmp_path / "d.csv", HEADER + "\na.jpg,1,63,10,100,0,-30,10\na.jpg,2,63,10,100,0,-30,10\n"))


def test_rotation_sequences_match_the_geometry():
    """io interpolates on its own Euler sequences: each must differ from the geometry's
    attitude only by a constant left factor, or slerp would follow another path."""
    angles = np.array([[12.0, -35.0, 200.0], [-5.0, 60.0, 17.0]])  # roll, pitch, yaw
    left = []
    for roll, pitch, yaw in angles:
        ours = Rotation.from_euler("YXZ", [yaw, pitch, roll], degrees=True)
        left.append((camera_attitude(yaw, pitch, roll) * ours.inv()).as_matrix())
        assert np.allclose(Rotation.from_euler("ZYX", [yaw, pitch, roll], degrees=True).as_matrix(),
                           body_attitude(roll, pitch, yaw).as_matrix(), atol=1e-12)
    assert np.allclose(left[0], left[1], atol=1e-12)
