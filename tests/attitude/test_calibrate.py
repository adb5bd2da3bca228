"""Automated calibration (3.3.3): intrinsics and mount rotation from a pan-tilt sweep."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from seacam.attitude.calibration import CalibrationConfig, calibrate_sweep, ptu_from_camera
from seacam.terrain import read_dsm
from seacam.attitude.estimator.estimate import synthetic_skyline
from seacam.terrain.skyline_elements import SkylineConfig, skyline_elements
from seacam.errors import BadInputError
from seacam.geometry import Distortion, camera_attitude, camera_attitude_deg, load_camera, parse_camera
from seacam.geometry.camera import Camera

LAT, LON, ALT = 69.5919, 18.8214, 100.0
RTOL_FOCAL = 1e-4     # relative focal length error
ATOL_MOUNT_DEG = 0.002
ATOL_K1 = 2e-4
# Table 3.3's mount: roll 0.23, pitch -0.27, yaw -41.18 deg.
MOUNT = camera_attitude(-41.18 % 360.0, -0.27, 0.23)


@pytest.fixture(scope="module")
def sweep(real_data):
    dsm = read_dsm(real_data("dem", "N69E018.hgt"))
    elements = skyline_elements(dsm, LAT, LON, ALT, SkylineConfig(n_lines=2000))
    dense = skyline_elements(dsm, LAT, LON, ALT, SkylineConfig(n_lines=36000))
    spec = load_camera("lumix-gf6-45mm")
    k = spec.intrinsics
    # The true camera: focal lengths 2.5% and 2% shorter than the data sheet's, barrel k1.
    true_spec = replace(spec, intrinsics=replace(k, fx=k.fx * 0.975, fy=k.fy * 0.98),
                        distortion=Distortion(k1=-0.02))
    pans = np.repeat(np.arange(0.0, 40.0, 8.0), 3)
    tilts = np.tile([-2.0, 0.0, 2.0], 5)
    skylines = []
    for pan, tilt in zip(pans, tilts):
        camera = Camera.from_pose(true_spec, LAT, LON, ALT, MOUNT * ptu_from_camera(pan, tilt))
        pixels = synthetic_skyline(dense, camera)
        columns = np.arange(np.ceil(pixels[0, 0]), pixels[-1, 0])
        skylines.append((columns, np.interp(columns, pixels[:, 0], pixels[:, 1])))
    start = Camera.from_pose(spec, LAT, LON, ALT, camera_attitude(0.0, 0.0, 0.0))
    return skylines, pans, tilts, elements, start, true_spec


def test_ptu_rotation_is_pan_then_tilt():
    """Pan turns the heading, tilt the elevation, like yaw and pitch of the camera."""
    yaw, pitch, roll = camera_attitude_deg(MOUNT * ptu_from_camera(0.0, 0.0))
    assert (yaw, pitch, roll) == pytest.approx((318.82, -0.27, 0.23), abs=1e-9)
    level = camera_attitude(100.0, 0.0, 0.0)
    assert camera_attitude_deg(level * ptu_from_camera(30.0, 5.0)) == pytest.approx((130.0, 5.0, 0.0), abs=1e-9)


def test_recovers_focal_lengths_k1_and_mount(sweep):
    skylines, pans, tilts, elements, start, true_spec = sweep
    result = calibrate_sweep(skylines, pans, tilts, elements, start, CalibrationConfig(fit_k1=True))
    truth = true_spec.intrinsics
    assert result.intrinsics.fx == pytest.approx(truth.fx, rel=RTOL_FOCAL)
    assert result.intrinsics.fy == pytest.approx(truth.fy, rel=RTOL_FOCAL)
    assert result.distortion.k1 == pytest.approx(-0.02, abs=ATOL_K1)
    assert result.mount_deg == pytest.approx((318.82, -0.27, 0.23), abs=ATOL_MOUNT_DEG)
    assert result.residual_px < 0.05 < result.initial_residual_px
    assert result.per_image_residual_px.shape == (15,)
    # The camera file it writes reads back as the fitted camera.
    spec = parse_camera(result.camera_toml("fitted"))
    assert spec.intrinsics.fx == pytest.approx(result.intrinsics.fx, rel=1e-9)
    assert spec.distortion.k1 == pytest.approx(result.distortion.k1, rel=1e-6)


def test_without_k1_the_distortion_stays_in_the_residual(sweep):
    skylines, pans, tilts, elements, start, true_spec = sweep
    result = calibrate_sweep(skylines, pans, tilts, elements, start, CalibrationConfig(fit_k1=False))
    assert result.distortion.k1 == 0.0
    assert result.intrinsics.fx == pytest.approx(true_spec.intrinsics.fx, rel=2e-3)
    assert result.mount_deg == pytest.approx((318.82, -0.27, 0.23), abs=0.01)


def test_bad_sweep(sweep):
    skylines, pans, tilts, elements, start, _ = sweep
    with pytest.raises(BadInputError, match="sweep"):
        calibrate_sweep(skylines[:3], pans[:2], tilts[:3], elements, start)
    with pytest.raises(BadInputError, match="finite"):
        calibrate_sweep(skylines[:2], [0.0, np.nan], [0.0, 0.0], elements, start)
