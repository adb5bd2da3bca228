import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seacam.geometry import Camera, camera_attitude, load_camera
from seacam.geometry.objects import STANDARD_OBJECTS, apparent_size_px, convex_widths

TAU2 = load_camera("flir-tau2-19mm")
FC350 = load_camera("dji-fc350")
ATOL_PX = 1e-6


def nadir(spec, altitude_m, lat=63.0):
    return Camera.from_pose(spec, lat, 9.0, altitude_m, camera_attitude(0.0, -90.0, 0.0))


def centre(spec):
    return np.array([[spec.intrinsics.cx, spec.intrinsics.cy]])


def test_tau2_pixel_covers_17_9_cm_at_200_m_nadir():
    across, along = nadir(TAU2, 200.0).pixel_size_m(centre(TAU2))
    assert across[0] == pytest.approx(0.179, abs=0.0005) and along[0] == pytest.approx(0.179, abs=0.0005)


def test_table_5_6_object_sizes_at_240_m():
    # Table 5.6 (vertical photo at 240 m): pallet 5.7 x 3.8 px, buoy 2.9 x 2.9 px. Those
    # figures match 235 m (the data set's lowest altitude) to 1 %; at 240 m exact geometry
    # gives 2-4 % less. Both are checked.
    for altitude, tolerance in ((240.0, 0.045), (235.0, 0.02)):
        camera = nadir(TAU2, altitude)
        foot = camera.back_project_sea(centre(TAU2))[0]
        small, large = apparent_size_px(camera, STANDARD_OBJECTS["pallet"], foot)
        assert large == pytest.approx(5.7, rel=tolerance) and small == pytest.approx(3.8, rel=tolerance)
        buoy = apparent_size_px(camera, STANDARD_OBJECTS["buoy"], foot)
        assert buoy[0] == pytest.approx(2.9, rel=tolerance + 0.01)


def test_observed_area_of_a_16_pixel_buoy_is_0_52_m2():
    # thesis 6.2.3: 16 pixels of 17.9 cm "give 0.52 m^2" (16 x 0.179^2 = 0.513, printed
    # rounded up), against a true 0.28 m^2
    camera = nadir(TAU2, 200.0)
    block = np.array([(u, v) for u in range(318, 322) for v in range(254, 258)], float)
    assert camera.observed_area_m2(block) == pytest.approx(16 * 0.179**2, abs=0.002)
    assert camera.observed_area_m2(block, "center") == pytest.approx(16 * 0.179**2, abs=0.002)


def test_nadir_footprint_is_the_sensor_scaled():
    camera = nadir(TAU2, 200.0)
    polygon = camera.footprint_ned(64)
    x, y = polygon[:, 1], polygon[:, 0]
    area = 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))
    across, along = TAU2.intrinsics.nadir_footprint_m(200.0)
    assert area == pytest.approx(across * along, rel=1e-4)


def test_rays_above_the_horizon_give_nan_not_garbage():
    camera = Camera.from_pose(FC350, 63.0, 9.0, 120.0, camera_attitude(10.0, 0.0, 0.0))
    top = camera.back_project_sea([[1920.0, 0.0]])
    assert np.isnan(top).all()
    # just below the horizon a ray still lands, tens of km away
    dip = camera.horizon_dip_rad()
    ray_below = np.array([[math.cos(dip + 1e-4) * math.cos(0.17), math.cos(dip + 1e-4) * math.sin(0.17), math.sin(dip + 1e-4)]])
    pixel = camera.project_directions(ray_below)
    assert np.isfinite(camera.back_project_sea(pixel)).all()
    ray_above = np.array([[math.cos(dip - 1e-4) * math.cos(0.17), math.cos(dip - 1e-4) * math.sin(0.17), math.sin(dip - 1e-4)]])
    assert np.isnan(camera.back_project_sea(camera.project_directions(ray_above))).all()


def test_points_behind_the_camera_give_nan():
    camera = Camera.from_pose(FC350, 63.0, 9.0, 120.0, camera_attitude(0.0, -10.0, 0.0))
    assert np.isnan(camera.project_ned([[-500.0, 0.0, 0.0]])).all()


poses = st.tuples(
    st.floats(0, 360), st.floats(-90, 20), st.floats(-30, 30), st.floats(20, 3000),
    st.floats(0, 3839), st.floats(0, 2159),
)
lenses = st.tuples(
    st.floats(-0.2, 0.2), st.floats(-0.05, 0.05), st.floats(-0.002, 0.002), st.floats(-0.002, 0.002),
    st.floats(-0.02, 0.02),
)


@settings(max_examples=150, deadline=None)
@given(poses, lenses)
def test_project_back_project_round_trip(pose, coefficients):
    """Every coefficient, every pitch from nadir to above the horizon; lenses that fold
    inside the image are refused (the round trip is defined only where the lens is
    monotonic)."""
    yaw, pitch, roll, altitude, u, v = pose
    from hypothesis import assume

    from seacam.errors import BadInputError
    from seacam.geometry import Distortion

    try:
        spec = replace(FC350, distortion=Distortion(*coefficients))
    except BadInputError:
        assume(False)
    camera = Camera.from_pose(spec, 63.0, 9.0, altitude, camera_attitude(yaw, pitch, roll))
    point = camera.back_project_sea([[u, v]])
    if not np.isfinite(point).all():
        assert pitch > -90 + FC350.intrinsics.fov_deg[1] / 2  # only a camera seeing the horizon misses the sea
        return
    assert np.allclose(camera.project_ned(point), [[u, v]], atol=1e-6)
    ray = camera.pixel_rays_ned([[u, v]])
    assert np.allclose(camera.project_directions(ray), [[u, v]], atol=1e-6)


def test_camera_to_object_angle_eq_4_2():
    camera = Camera.from_pose(FC350, 63.0, 9.0, 100.0, camera_attitude(0.0, -45.0, 0.0))
    angle = camera.camera_to_object_angle_rad(np.array([[100.0, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    assert np.allclose(np.degrees(angle), [45.0, 0.0], atol=1e-9)


def _horizon_line(camera):
    pixels = camera.horizon_pixels(7200)
    slope, intercept = np.polyfit(pixels[:, 0], pixels[:, 1], 1)
    return slope, intercept


def test_positive_pitch_moves_the_horizon_down_the_image():
    base = Camera.from_pose(FC350, 63.0, 9.0, 120.0, camera_attitude(0.0, 0.0, 0.0))
    up = base.with_attitude(camera_attitude(0.0, 5.0, 0.0))
    assert _horizon_line(up)[1] > _horizon_line(base)[1] + 100


def test_positive_roll_turns_the_horizon_counter_clockwise():
    camera = Camera.from_pose(FC350, 63.0, 9.0, 120.0, camera_attitude(0.0, 0.0, 5.0))
    slope, _ = _horizon_line(camera)
    # image rows grow downwards: a horizon rising to the right (negative slope) has turned
    # counter-clockwise as a viewer sees the image
    assert slope == pytest.approx(-math.tan(math.radians(5.0)) * FC350.intrinsics.fy / FC350.intrinsics.fx, rel=0.05)


def test_horizon_sits_at_the_dip_below_a_level_camera():
    camera = Camera.from_pose(TAU2, 63.0, 9.0, 120.0, camera_attitude(0.0, 0.0, 0.0))
    pixels = camera.horizon_pixels()
    row_at_centre = np.interp(TAU2.intrinsics.cx, pixels[:, 0], pixels[:, 1])
    expected = TAU2.intrinsics.cy + TAU2.intrinsics.fy * math.tan(camera.horizon_dip_rad())
    assert row_at_centre == pytest.approx(expected, abs=1e-3)


def test_locate_agrees_with_the_frame():
    camera = Camera.from_pose(FC350, 63.4, 10.4, 65.0, camera_attitude(45.0, -20.0, 0.0))
    where = camera.locate(np.array([[1919.5, 1079.5]]))
    # refraction bends the line of sight by ~1e-4 deg over 180 m; without it, exactly 70
    assert where.camera_to_object_angle_deg[0] == pytest.approx(70.0, abs=1e-3)
    geometric = replace(camera, refraction=0.0).locate(np.array([[1919.5, 1079.5]]))
    assert geometric.camera_to_object_angle_deg[0] == pytest.approx(70.0, abs=1e-9)
    assert where.azimuth_deg[0] == pytest.approx(45.0, abs=1e-6)
    ned = camera.frame.geodetic_to_ned(where.lat_deg[0], where.lon_deg[0], 0.0)
    assert np.allclose(ned, where.points_ned[0], atol=0.01)


def test_convex_widths_of_a_rectangle():
    rectangle = np.array([[0, 0], [4, 0], [4, 1], [0, 1]], float)
    small, large = convex_widths(rectangle @ np.array([[0.8, 0.6], [-0.6, 0.8]]))
    assert small == pytest.approx(1.0, abs=1e-6) and large == pytest.approx(4.0, abs=1e-6)


def test_slant_view_shrinks_a_flat_pallet_along_the_line_of_sight():
    camera = Camera.from_pose(FC350, 63.0, 9.0, 65.0, camera_attitude(0.0, -20.0, 0.0))
    foot = camera.back_project_sea(centre(FC350))[0]
    small, large = apparent_size_px(camera, STANDARD_OBJECTS["pallet"], foot, heading_deg=90.0)
    pixel_across, pixel_along = camera.pixel_size_m(centre(FC350))
    assert large == pytest.approx(1.2 / pixel_across[0], rel=0.02)
    assert small == pytest.approx(0.8 / pixel_along[0], rel=0.02)


def test_horizon_pixels_with_a_margin_reach_past_the_edge_columns():
    camera = Camera.from_pose(TAU2, 63.0, 9.0, 120.0, camera_attitude(0.0, 0.0, 2.0))
    inside = camera.horizon_pixels(3600)
    wider = camera.horizon_pixels(3600, margin_px=20.0)
    assert inside[:, 0].min() >= -0.5 and wider[:, 0].min() < -10 and wider[:, 0].max() > 639 + 10
