from dataclasses import replace

import numpy as np
import pytest

from seacam.errors import BadInputError
from seacam.geometry import Camera, Distortion, camera_attitude, load_camera
from seacam.geometry.resection import resect

ATOL_DEG = 1e-7
FC350 = load_camera("dji-fc350")


def synthetic_gcps(camera, rng, n=10):
    """``n`` points on or above the sea that the camera sees (below its horizon)."""
    points = np.empty((0, 3))
    while len(points) < n:
        pixels = rng.uniform([100, 100], [3740, 2100], (4 * n, 2))
        on_sea = camera.back_project_sea(pixels)
        points = np.vstack([points, on_sea[np.isfinite(on_sea[:, 0])]])
    points = points[:n]
    points[:, 2] -= rng.uniform(0, 40, n)  # some points above the sea (buildings, masts)
    return points, camera.project_ned(points)


@pytest.mark.parametrize("attitude", [(123.4, -25.3, 1.7), (359.0, -60.0, -8.0), (10.0, -3.0, 0.5)])
def test_resection_recovers_the_attitude_exactly_from_no_initial_guess(attitude, rng):
    truth = Camera.from_pose(FC350, 63.4, 10.4, 80.0, camera_attitude(*attitude))
    points, pixels = synthetic_gcps(truth, rng)
    result = resect(truth.with_attitude(camera_attitude(0, 0, 0)), points, pixels)
    yaw, pitch, roll = result.attitude_deg
    assert (yaw - attitude[0] + 180) % 360 - 180 == pytest.approx(0, abs=ATOL_DEG)
    assert pitch == pytest.approx(attitude[1], abs=ATOL_DEG) and roll == pytest.approx(attitude[2], abs=ATOL_DEG)
    assert result.rmse_px < 1e-6


def test_resection_fits_focal_length_and_k1(rng):
    truth_spec = replace(FC350, distortion=Distortion(k1=-0.05))
    truth = Camera.from_pose(truth_spec, 63.4, 10.4, 80.0, camera_attitude(40.0, -30.0, 2.0))
    points, pixels = synthetic_gcps(truth, rng, 20)
    wrong = replace(FC350, intrinsics=replace(FC350.intrinsics, fx=FC350.intrinsics.fx * 1.04, fy=FC350.intrinsics.fy * 1.04))
    result = resect(truth.with_spec(wrong), points, pixels, fit=("focal", "k1"))
    assert result.fitted["fx_px"] == pytest.approx(FC350.intrinsics.fx, rel=1e-7)
    assert result.fitted["k1"] == pytest.approx(-0.05, abs=1e-8)
    assert np.allclose(result.attitude_deg, (40.0, -30.0, 2.0), atol=1e-6)


def test_resection_survives_an_outlier(rng):
    truth = Camera.from_pose(FC350, 63.4, 10.4, 80.0, camera_attitude(200.0, -35.0, -1.0))
    points, pixels = synthetic_gcps(truth, rng, 12)
    noisy = pixels + rng.normal(0, 0.3, pixels.shape)
    noisy[3] += (150.0, -90.0)  # a mistyped GCP
    result = resect(truth, points, noisy)
    assert np.allclose(result.attitude_deg, (200.0, -35.0, -1.0), atol=0.01)
    assert not result.inlier[3] and result.inlier.sum() == 11


def test_two_objects_correct_an_imu_attitude(rng):
    # thesis 5.2.5: roll and pitch corrected from the boat and pallet with known positions
    truth = Camera.from_pose(FC350, 63.4, 10.4, 64.0, camera_attitude(75.0, -40.0, 1.2))
    points, pixels = synthetic_gcps(truth, rng, 2)
    imu = truth.with_attitude(camera_attitude(76.5, -41.5, 0.0))
    result = resect(imu, points, pixels, use_initial_attitude=True)
    assert np.allclose(result.attitude_deg, (75.0, -40.0, 1.2), atol=1e-6)


def test_too_few_points_name_the_field(rng):
    truth = Camera.from_pose(FC350, 63.4, 10.4, 80.0, camera_attitude(0, -30, 0))
    points, pixels = synthetic_gcps(truth, rng, 2)
    with pytest.raises(BadInputError, match="points"):
        resect(truth, points, pixels, fit=("focal", "k1"))
    with pytest.raises(BadInputError, match="fit"):
        resect(truth, points, pixels, fit=("zoom",))
