"""Sea scenes: the TOML format, its errors, the camera path, the built-ins."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seacam.cli import main
from seacam.errors import BadInputError
from seacam.sim.scene_file import load_scene, parse_scene, scene_names
from seacam.sim.sun import sun_position_deg

BASE = """
name = "t"
frames = 3
[camera]
name = "flir-tau2-19mm"
render = "thermal"
[path]
altitude_m = 240.0
camera_attitude_deg = [0.0, -90.0, 0.0]
"""


def test_every_builtin_scene_loads_with_its_thesis_camera():
    names = scene_names()
    assert {"visible-flight", "thermal-flight", "aerostat-ice", "vibration-5um", "vibration-40um"} <= set(names)
    visible = load_scene("visible-flight")
    assert visible.frames == 2000 and visible.kind == "visible" and visible.camera.intrinsics.width == 3840
    assert 63.0 <= visible.camera_at(0.0).altitude_m <= 65.0
    thermal = load_scene("thermal-flight")
    assert thermal.kind == "thermal" and {o.cls for o in thermal.objects} == {"boat", "pallet", "person", "buoy"}
    altitudes = [thermal.camera_at(thermal.frame_time_s(i)).altitude_m for i in (0, 1999)]
    assert 235.0 <= min(altitudes) and max(altitudes) <= 250.0
    ice = load_scene("aerostat-ice")
    assert ice.camera.name.startswith("FLIR CM3") and ice.camera_at(0.0).altitude_m == pytest.approx(120.0, abs=0.1)
    assert sum(o.cls == "ice" for o in ice.objects) >= 50


def test_a_straight_track_moves_at_its_speed_and_a_turning_one_closes_its_circle():
    scene = parse_scene(BASE.replace("[path]", "[path]\nspeed_mps = 20.0\nheading_deg = 90.0"))
    a, b = scene.camera_at(0.0).position_ned, scene.camera_at(10.0).position_ned
    assert b[1] - a[1] == pytest.approx(200.0, rel=1e-4) and abs(b[0] - a[0]) < 1e-6
    turning = parse_scene(BASE.replace("[path]", "[path]\nspeed_mps = 18.0\nturn_rate_deg_s = 4.0"))
    lap = 360.0 / 4.0
    start, half, full = (turning.camera_at(t).position_ned for t in (0.0, lap / 2, lap))
    assert np.linalg.norm(full[:2] - start[:2]) < 1e-6
    # the diameter of a circle flown at v and rate w is 2 v / w (along the sea; 240 m up it is
    # (R + h) / R longer in the local frame, 4e-5)
    assert np.linalg.norm(half[:2] - start[:2]) == pytest.approx(2 * 18.0 / math.radians(4.0), rel=1e-4)


def test_vibration_in_micrometres_turns_the_image_by_that_much_on_the_focal_plane():
    text = BASE + "[[path.vibration]]\naxis = 'pitch'\namplitude_um = 34.0\nfrequency_hz = 50.0\n"
    scene = parse_scene(text)
    centre = np.array([[319.5, 255.5]])
    sea_point = scene.camera_at(0.0).back_project_sea(centre)
    peak = scene.camera_at(1.0 / 200.0).project_ned(sea_point)  # a quarter period: the full amplitude
    assert abs(peak[0, 1] - centre[0, 1]) == pytest.approx(34.0 / 17.0, rel=1e-3)  # 17 um pixels


@pytest.mark.parametrize("extra, field", [
    ("[[objects]]\nclass='buoy'\nnorth_m=0\neast_m=0\n[[objects]]\nclass='boat'\nnorth_m=0\neast_m=0\n"
     "[[objects]]\nclass='pallet'\nnorth_m=1\neast_m=1\nlength_m=0\n", "objects[2].length_m: must be > 0"),
    ("[[objects]]\nclass='whale'\nnorth_m=0\neast_m=0\n", "objects[0].class"),
    ("[[objects]]\nclass='ice'\noutline_m=[[0,0],[1,1],[0,1],[1,0]]\n", "objects[0].outline_m"),
    ("[sea]\nwind_speed_mps = -3\n", "sea.wind_speed_mps"),
    ("[sea]\ncolour = 'blue'\n", "sea.colour: unknown field"),
])
def test_bad_scene_fields_are_named(extra, field):
    with pytest.raises(BadInputError, match=field.replace("[", r"\[").replace("]", r"\]")):
        parse_scene(BASE + extra)


def test_bad_scene_file_exits_2_naming_the_field(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(BASE + "[[objects]]\nclass='buoy'\nnorth_m=0\neast_m=0\n[[objects]]\nclass='boat'\n"
                    "north_m=0\neast_m=0\n[[objects]]\nclass='pallet'\nnorth_m=1\neast_m=1\nlength_m=-2\n")
    assert main(["sim", "render", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "objects[2].length_m: must be > 0" in err and len(err.strip().splitlines()) == 1


def test_a_camera_that_sees_no_sea_is_refused():
    with pytest.raises(BadInputError, match="sees no sea"):
        parse_scene(BASE.replace("[0.0, -90.0, 0.0]", "[0.0, 40.0, 0.0]"))


def test_sun_position_matches_known_positions():
    from datetime import datetime, timezone

    # June solstice, Greenwich, 12:00 UTC: elevation 90 - 51.48 + 23.44 = 61.96 deg, due south
    elevation, azimuth = sun_position_deg(datetime(2024, 6, 21, 12, 0, tzinfo=timezone.utc), 51.48, 0.0)
    assert elevation == pytest.approx(61.96, abs=0.2) and azimuth == pytest.approx(180.0, abs=1.5)
    scene = parse_scene(BASE.replace('name = "t"', 'name = "t"\nstart_time = "2024-06-21T12:00:00Z"\n'
                                     'lat_deg = 51.48\nlon_deg = 0.0'))
    assert scene.sun_elevation_deg == pytest.approx(elevation)
