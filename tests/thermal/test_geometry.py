"""Observed area and position of a detected object (thesis 6.2.3)."""

import numpy as np

from seacam.geometry import Camera, camera_attitude, load_camera
from seacam.thermal import object_geometry
from seacam.thermal.chips import ChipConfig, chip_side_px


def nadir_camera(altitude_m: float) -> Camera:
    return Camera.from_pose(load_camera("flir-tau2-19mm"), 63.44, 10.35, altitude_m, camera_attitude(0.0, -90.0, 0.0))


def test_buoy_in_16_pixels_at_200_m_is_0_52_m2():
    # thesis 6.2.3 / fig. 6.9: 60 cm buoy over 4 x 4 pixels of 17.9 cm -> 0.52 m^2
    u, v = np.meshgrid(np.arange(318, 322), np.arange(254, 258))
    g = object_geometry(nadir_camera(200.0), np.column_stack([u.ravel(), v.ravel()]))
    assert abs(g.pixel_m - 0.179) < 0.001
    assert abs(g.area_m2 - 0.52) < 0.01
    assert abs(g.distance_m - 200.0) < 0.1 and g.angle_deg < 0.1


def test_position_and_angle_off_centre_match_the_camera():
    camera = nadir_camera(235.0)
    pixels = np.array([[600.0, 40.0], [601.0, 40.0]])
    g = object_geometry(camera, pixels)
    where = camera.locate(pixels.mean(axis=0)[None])
    assert np.isclose(g.lat_deg, where.lat_deg[0]) and np.isclose(g.lon_deg, where.lon_deg[0])
    # closed form at nadir: tan(angle) = offset / f
    offset = np.hypot(600.5 - 319.5, 40 - 255.5)
    assert abs(np.tan(np.radians(g.angle_deg)) - offset / camera.intrinsics.fx) < 1e-3


def test_chip_side_covers_the_largest_object_at_any_altitude():
    config = ChipConfig(largest_object_m=8.0, margin_m=1.0)
    for altitude in (100.0, 235.0, 400.0):
        pixel_m = altitude / nadir_camera(altitude).intrinsics.fx
        side = chip_side_px(pixel_m, config)
        assert side * pixel_m >= 10.0 > (side - 1) * pixel_m
