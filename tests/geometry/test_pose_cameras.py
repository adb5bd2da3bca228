"""Pose records -> cameras (seacam.geometry.poses): each frame of a pose table gives its own
camera, checked against closed forms, the body+mount form against the camera form, the
real Holmenkollen navigation against its surveyed light pole, and the CLI's --poses.
(Named test_pose_cameras.py: tests/io/test_poses.py holds the same basename.)"""

import json
from pathlib import Path

import numpy as np
import pytest
from pyproj import Geod
from scipy.spatial.transform import Rotation

from seacam.cli.main import main
from seacam.errors import BadInputError
from seacam.geometry.cameras import CameraSpec
from seacam.geometry.intrinsics import Distortion, Intrinsics
from seacam.geometry.navfile import read_tek5030_camera
from seacam.geometry.orientation import Mount, body_attitude, body_attitude_deg, camera_attitude_deg
from seacam.geometry.poses import camera_from_pose, pose_from_sources
from seacam.io.poses import Pose, PoseTable, pose_table_csv, read_pose_table
from seacam.io.tables import csv_text

F_PX, CX, CY = 1000.0, 640.0, 480.0
SPEC = CameraSpec("pinhole", Intrinsics(F_PX, F_PX, CX, CY, 1280, 960), Distortion(), "test")
GEOD = Geod(ellps="WGS84")
ATOL_PX = 1e-3
HEADER = "file,time_s,lat_deg,lon_deg,alt_m,roll_deg,pitch_deg,yaw_deg"
TOML = 'name = "pinhole"\nwidth_px = 1280\nheight_px = 960\nfx_px = 1000.0\nfy_px = 1000.0\ncx_px = 640.0\ncy_px = 480.0\n'

# Three frames of a nadir camera at different places, heights and headings
FRAMES = [("f1.jpg", 0.0, 63.40, 10.40, 100.0, 0.0), ("f2.jpg", 1.0, 63.41, 10.42, 150.0, 70.0),
          ("f3.jpg", 2.0, 63.42, 10.45, 80.0, 200.0)]


def nadir_pixel_of_point_ahead(altitude_m: float, distance_m: float) -> tuple[float, float]:
    """A nadir camera with heading psi sees a sea point distance_m ahead along psi from its foot
    above the image centre by f d / h (flat sea; the earth's curvature is 1e-5 m here)."""
    return CX, CY - F_PX * distance_m / altitude_m


def point_ahead(lat, lon, heading_deg, distance_m):
    lon2, lat2, _ = GEOD.fwd(lon, lat, heading_deg, distance_m)
    return lat2, lon2


def test_each_frame_projects_a_known_point_to_its_known_pixel(tmp_path):
    rows = [f"{name},{t},{lat},{lon},{alt},0,-90,{yaw}" for name, t, lat, lon, alt, yaw in FRAMES]
    (tmp_path / "p.csv").write_text(HEADER + "\n" + "\n".join(rows) + "\n")
    table = read_pose_table(tmp_path / "p.csv")
    for name, _, lat, lon, alt, yaw in FRAMES:
        camera = camera_from_pose(SPEC, table.for_name(name), refraction=0.0)
        # a nadir camera's image top points along its yaw
        plat, plon = point_ahead(lat, lon, yaw, 10.0)
        pixel = camera.project_geodetic([plat], [plon], [0.0])[0]
        assert pixel == pytest.approx(nadir_pixel_of_point_ahead(alt, 10.0), abs=ATOL_PX), name
        foot = camera.project_geodetic([lat], [lon], [0.0])[0]
        assert foot == pytest.approx((CX, CY), abs=1e-6), name


def test_body_and_mount_give_the_camera_form_camera(rng):
    for _ in range(25):
        body = (rng.uniform(-40, 40), rng.uniform(-40, 40), rng.uniform(0, 360))
        mount = Mount.from_angles_deg(rng.uniform(-180, 180), rng.uniform(-89, 0), rng.uniform(-30, 30))
        m_yaw, m_pitch, m_roll = mount.angles_deg()
        body_pose = Pose("x", 0.0, 63.4, 10.4, 120.0, body, "body", (m_roll, m_pitch, m_yaw))
        yaw, pitch, roll = camera_attitude_deg(mount.ned_from_camera(body_attitude(*body)))
        camera_pose = Pose("x", 0.0, 63.4, 10.4, 120.0, (roll, pitch, yaw))
        a, b = camera_from_pose(SPEC, body_pose), camera_from_pose(SPEC, camera_pose)
        assert np.allclose(a.ned_from_camera.as_matrix(), b.ned_from_camera.as_matrix(), atol=1e-9)
        assert np.allclose(a.position_ned, b.position_ned, atol=1e-9)


def test_the_lever_arm_moves_the_camera_in_body_axes():
    """A camera 2 m forward of the body origin, heading east, level: 2 m east of it."""
    pose = Pose("x", 0.0, 63.4, 10.4, 120.0, (0.0, 0.0, 90.0), "body", (0.0, -90.0, 0.0), (2.0, 0.0, 0.0))
    plain = Pose("x", 0.0, 63.4, 10.4, 120.0, (0.0, 0.0, 90.0), "body", (0.0, -90.0, 0.0))
    shift = camera_from_pose(SPEC, pose).position_ned - camera_from_pose(SPEC, plain).position_ned
    assert shift == pytest.approx([0.0, 2.0, 0.0], abs=1e-9)


def test_an_interpolated_frame_sees_the_closed_form_pixel():
    """Halfway between two nadir poses with the same heading, the camera is at the mean
    height and its foot is at the mean position."""
    table = PoseTable((Pose("a", 0.0, 63.40, 10.40, 100.0, (0, -90, 30)), Pose("b", 2.0, 63.40, 10.40, 140.0, (0, -90, 30))))
    camera = camera_from_pose(SPEC, table.at_time(1.0), refraction=0.0)
    plat, plon = point_ahead(63.40, 10.40, 30.0, 12.0)
    assert camera.project_geodetic([plat], [plon], [0.0])[0] == pytest.approx(nadir_pixel_of_point_ahead(120.0, 12.0), abs=ATOL_PX)


def test_sources_are_exclusive_and_named():
    with pytest.raises(BadInputError) as caught:
        pose_from_sources()
    assert caught.value.field == "--poses/--ulog/--photo"
    with pytest.raises(BadInputError) as caught:
        pose_from_sources(poses=Path("a.csv"), photo=Path("b.jpg"))
    assert "--poses and --photo" in caught.value.problem


def test_cli_project_with_poses_gives_each_frames_pixel(tmp_path, capsys):
    rows = [f"{name},{t},{lat},{lon},{alt},0,-90,{yaw}" for name, t, lat, lon, alt, yaw in FRAMES]
    (tmp_path / "p.csv").write_text(HEADER + "\n" + "\n".join(rows) + "\n")
    (tmp_path / "cam.toml").write_text(TOML)
    for name, _, lat, lon, alt, yaw in FRAMES:
        plat, plon = point_ahead(lat, lon, yaw, 10.0)
        code = main(["camera", "project", "--camera", str(tmp_path / "cam.toml"), "--poses", str(tmp_path / "p.csv"),
                     "--frame", name, "--point", f"{plat!r},{plon!r},0", "--refraction", "0", "--json"])
        record = json.loads(capsys.readouterr().out)[0]
        assert code == 0 and (record["u_px"], record["v_px"]) == pytest.approx(nadir_pixel_of_point_ahead(alt, 10.0), abs=ATOL_PX)


def test_cli_locate_with_poses_at_a_time(tmp_path, capsys):
    """At t = 1 s, halfway, the nadir camera is 120 m up: a pixel 100 px above the centre
    lies 120 * 100 / 1000 = 12 m north of its foot."""
    (tmp_path / "p.csv").write_text(HEADER + "\na,0,63.4,10.4,100,0,-90,0\nb,2,63.4,10.4,140,0,-90,0\n")
    (tmp_path / "cam.toml").write_text(TOML)
    code = main(["camera", "locate", "--camera", str(tmp_path / "cam.toml"), "--poses", str(tmp_path / "p.csv"),
                 "--time-s", "1", "--pixel", f"{CX},{CY - 100}", "--refraction", "0", "--json"])
    record = json.loads(capsys.readouterr().out)[0]
    assert code == 0 and record["ground_distance_m"] == pytest.approx(12.0, abs=1e-4)
    assert record["azimuth_deg"] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("extra, flag", [
    (["--time-s", "5"], "--time-s"),                       # outside the table's span
    (["--frame", "zz.jpg"], "file"),                       # not in the table
    (["--frame", "a", "--position", "63,10,100"], "--position"),  # two pose sources
    ([], "--frame/--time-s"),
])
def test_cli_pose_errors_exit_2_with_one_line(tmp_path, capsys, extra, flag):
    (tmp_path / "p.csv").write_text(HEADER + "\na,0,63.4,10.4,100,0,-90,0\nb,2,63.4,10.4,140,0,-90,0\n")
    code = main(["camera", "locate", "--camera", "dji-fc350", "--poses", str(tmp_path / "p.csv"), *extra, "--pixel", "1,1"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and flag in err


POLE_LAT, POLE_LON, POLE_HEIGHT_M = 59.963516, 10.667307, 321.0


def holmenkollen_pose_table(paths: list[Path]) -> PoseTable:
    """The tek5030 navigation as a body+mount pose table: body angles, and the file's
    camera->body rotation re-expressed as seacam mount angles."""
    rows = []
    for i, txt in enumerate(paths):
        v = [float(x) for x in txt.read_text().split()]
        mount = Mount(Rotation.from_euler("ZYX", v[11:14][::-1]), np.array(v[8:11]))
        m_yaw, m_pitch, m_roll = mount.angles_deg()
        body = body_attitude_deg(Rotation.from_euler("ZYX", v[17:20][::-1]))
        rows.append(Pose(txt.with_suffix(".jpg").name, float(i), v[14], v[15], v[16], body, "body",
                         (m_roll, m_pitch, m_yaw), tuple(v[8:11])))
    return PoseTable(tuple(rows))


def test_holmenkollen_pose_table_projects_the_light_pole_onto_itself(real_data, tmp_path):
    """Written as a CSV and read back, the body+mount table gives every frame the camera
    of its navigation file (which tests/geometry/test_holmenkollen.py finds on the pole in
    the photo): the pole lands inside every frame, within 1e-6 px of that projection."""
    paths = sorted(real_data("holmenkollen").glob("*.txt"))
    assert len(paths) == 22
    header, rows = pose_table_csv(holmenkollen_pose_table(paths))
    (tmp_path / "holmenkollen.csv").write_text(csv_text(header, rows))
    table = read_pose_table(tmp_path / "holmenkollen.csv")
    for txt in paths:
        nav = read_tek5030_camera(txt, 1404, 936)
        camera = camera_from_pose(nav.spec, table.for_name(txt.with_suffix(".jpg").name), refraction=0.0)
        pixel = camera.project_geodetic([POLE_LAT], [POLE_LON], [POLE_HEIGHT_M])
        assert camera.intrinsics.contains(pixel).all(), txt.name
        assert pixel == pytest.approx(nav.project_geodetic([POLE_LAT], [POLE_LON], [POLE_HEIGHT_M]), abs=1e-6), txt.name
        assert np.allclose(camera.ned_from_camera.as_matrix(), nav.ned_from_camera.as_matrix(), atol=1e-9)
