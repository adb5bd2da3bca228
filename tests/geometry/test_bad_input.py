"""Geometry-level bad input (issue 8, item 9): each is refused with BadInputError naming
the user's field, never a NaN, a traceback from a library, or a "successful" result."""

from __future__ import annotations

import numpy as np
import pytest

from seacam.errors import BadInputError
from seacam.geometry import Camera, Distortion, Intrinsics, Mount, body_attitude, camera_attitude, load_camera
from seacam.geometry.cameras import parse_camera
from seacam.geometry.geodesy import LocalFrame
from seacam.geometry.resection import _check_conditioning, resect

BASE = 'name = "x"\nwidth_px = 640\nheight_px = 512\n'
DATASHEET = BASE + "pixel_pitch_um = 17.0\nfocal_length_mm = 19.0\n"


@pytest.mark.parametrize("text, field", [
    (BASE + "pixel_pitch_um = 17.0\nfocal_length_mm = 1e-300\n", "focal_length_mm"),
    (BASE + "pixel_pitch_um = 17.0\nfocal_length_mm = 1e300\n", "focal_length_mm"),
    (BASE + "pixel_pitch_um = 1e-300\nfocal_length_mm = 19.0\n", "focal_length_mm"),
    (BASE + "hfov_deg = 179.9999\nvfov_deg = 30.0\n", "hfov_deg"),
    (BASE + "hfov_deg = 40.0\nvfov_deg = 1e-9\n", "vfov_deg"),
    (BASE + "fx_px = 1e-300\nfy_px = 500.0\n", "fx_px"),
    (BASE + "fx_px = 500.0\nfy_px = 1e300\n", "fy_px"),
    (BASE + "fx_px = inf\nfy_px = 500.0\n", "fx_px"),
    (BASE + "fx_px = 500.0\nfy_px = 500.0\ncx_px = nan\n", "cx_px"),
    (DATASHEET + "k1 = -50.0\n", "k1"),
    (DATASHEET + "k1 = -3.0\n", "k1"),
    (DATASHEET + "k2 = -400.0\n", "k2"),
    (DATASHEET + "k2 = nan\n", "k2"),
    (DATASHEET + "p1 = inf\n", "p1"),
    (BASE + "fx_px = 500.0\nfy_px = 500.0\nskew = -inf\n", "skew"),
])
def test_absurd_camera_files_name_the_field(text, field):
    with pytest.raises(BadInputError) as error:
        parse_camera(text, "cam.toml")
    assert error.value.field == field and error.value.where == "cam.toml"


def test_a_sane_strong_lens_is_still_accepted():
    # barrel distortion that stays monotonic over the whole image
    spec = parse_camera(DATASHEET + "k1 = -0.3\n")
    assert spec.distortion.k1 == -0.3


def test_folding_lens_refused_where_it_meets_the_image():
    from dataclasses import replace

    with pytest.raises(BadInputError, match="folds back inside the image") as error:
        replace(load_camera("dji-fc350"), distortion=Distortion(k1=-50.0))
    assert error.value.field == "k1"


def test_intrinsics_refuse_a_field_of_view_no_pinhole_has():
    with pytest.raises(BadInputError) as error:
        Intrinsics(1e-300, 500.0, 319.5, 255.5, 640, 512)
    assert error.value.field == "fx_px"
    with pytest.raises(BadInputError) as error:
        Intrinsics.from_datasheet(640, 512, 17.0, 1e-300)
    assert error.value.field == "focal_length_mm"


def test_lever_arm_under_the_sea_is_refused():
    spec = load_camera("dji-fc350")
    mount = Mount.from_angles_deg(0.0, -90.0, 0.0, lever_arm_m=(0.0, 0.0, 25.0))  # 25 m below the body
    with pytest.raises(BadInputError) as error:
        Camera.from_body_pose(spec, 63.0, 9.0, 20.0, body_attitude(0.0, 0.0, 0.0), mount)
    assert error.value.field == "lever_arm_m" and "under the sea" in error.value.problem
    # the same arm on a body high enough is fine
    camera = Camera.from_body_pose(spec, 63.0, 9.0, 30.0, body_attitude(0.0, 0.0, 0.0), mount)
    assert camera.altitude_m == pytest.approx(5.0, abs=1e-6)


@pytest.mark.parametrize("lon", [360.0, 400.0, -180.5, np.inf, np.nan])
def test_longitudes_outside_minus_180_to_360_are_refused(lon):
    with pytest.raises(BadInputError) as error:
        LocalFrame(63.0, lon)
    assert error.value.field == "lon_deg"
    camera = Camera.from_pose(load_camera("dji-fc350"), 63.0, 9.0, 100.0, camera_attitude(0.0, -10.0, 0.0))
    with pytest.raises(BadInputError) as error:
        camera.project_geodetic([63.01, 63.0], [9.0, lon], [0.0, 0.0])
    assert error.value.field == "lon_deg"


def test_longitudes_in_both_conventions_are_accepted():
    camera = Camera.from_pose(load_camera("dji-fc350"), 0.0, 359.99, 100.0, camera_attitude(90.0, -20.0, 0.0))
    east = camera.project_geodetic([0.0], [359.9995], [0.0])
    west = camera.project_geodetic([0.0], [-0.0005], [0.0])
    assert np.allclose(east, west, atol=1e-6) and np.isfinite(east).all()
    with pytest.raises(BadInputError) as error:
        camera.project_geodetic([95.0], [0.0], [0.0])
    assert error.value.field == "lat_deg"


def _gcp_setup():
    spec = load_camera("dji-fc350")
    truth = Camera.from_pose(spec, 63.0, 9.0, 120.0, camera_attitude(30.0, -30.0, 2.0))
    return truth


def test_identical_gcps_are_refused():
    truth = _gcp_setup()
    pixels = np.repeat([[1200.0, 900.0]], 6, axis=0)
    points = np.repeat(truth.back_project_sea(pixels[:1]), 6, axis=0)
    with pytest.raises(BadInputError, match="one line of sight") as error:
        resect(truth.with_attitude(camera_attitude(0, 0, 0)), points, pixels)
    assert error.value.field == "gcps"


def test_collinear_gcps_are_refused():
    truth = _gcp_setup()
    start, end = truth.back_project_sea([[300.0, 1200.0], [3500.0, 1800.0]])
    points = start + np.linspace(0.0, 1.0, 6)[:, None] * (end - start)
    pixels = truth.project_ned(points)
    with pytest.raises(BadInputError, match="on one line") as error:
        resect(truth.with_attitude(camera_attitude(0, 0, 0)), points, pixels)
    assert error.value.field == "gcps"
    # three of them and one off the line determine the attitude again
    good = np.vstack([points[:3], truth.back_project_sea([[2000.0, 300.0]])])
    result = resect(truth.with_attitude(camera_attitude(0, 0, 0)), good, truth.project_ned(good))
    assert max(abs(a - b) for a, b in zip(result.attitude_deg, truth.attitude_deg)) < 1e-6


@pytest.mark.parametrize("column, field", [(0, "u_px"), (1, "v_px")])
def test_gcp_pixels_far_outside_the_image_are_refused(column, field):
    truth = _gcp_setup()
    pixels = np.array([[300.0, 1200.0], [3500.0, 1800.0], [2000.0, 300.0], [1000.0, 2000.0]])
    points = truth.back_project_sea(pixels)
    pixels[2, column] = 1e200
    with pytest.raises(BadInputError) as error:
        resect(truth, points, pixels)
    assert error.value.field == field


def test_a_jacobian_that_does_not_determine_the_unknowns_is_refused():
    rng = np.random.default_rng(0)
    jacobian = rng.normal(size=(12, 4))
    _check_conditioning(jacobian, ("focal",))  # independent columns: fine
    jacobian[:, 3] = 2.0 * jacobian[:, 0] + 1e-12 * rng.normal(size=12)  # focal acts as a rotation
    with pytest.raises(BadInputError, match="condition number") as error:
        _check_conditioning(jacobian, ("focal",))
    assert error.value.field == "gcps"
