"""A prior for the sea method (issue 9, item 3): where the sea horizon can lie, from the
camera's altitude (the dip) and its attitude limits, keeps a straight cloud edge from
winning.

Truth: a thermal-looking sea horizon drawn from the ir-640x480-7.5mm camera's projected
horizon (30 m up, pitch -2, roll 2.5 deg) under a bright, straight cloud edge 60-120 px
above it, the strongest straight edge in the image.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from seacam.attitude.estimator.sea_horizon import horizon_band_rows, predicted_horizon_rows
from seacam.attitude.skyline.sea import sea_horizon
from seacam.geometry import Camera, camera_attitude, load_camera

from test_horizon import render_sea

# Inside the band the ranker, trained on images without such clouds, takes a line 5-6 px
# off the horizon on these drawn images: the band removes the cloud (60-150 px misses), not
# that.
BAND_MAE_PX = 8.0


def _cloudy_sea(camera, cloud_above_px, rng):
    width, height = camera.intrinsics.width, camera.intrinsics.height
    columns = np.arange(width, dtype=float)
    horizon = predicted_horizon_rows(camera, columns)
    image = render_sea(width, height, lambda x: np.interp(x, columns, horizon), rng).astype(np.float32) / 255
    r = np.arange(height)[:, None]
    edge = horizon[None, :] - cloud_above_px + 0.05 * (columns[None, :] - width / 2)
    cloud = np.clip((edge - r) / 2.0 + 0.5, 0.0, 1.0)
    texture = cv2.resize(rng.normal(0, 1, (height // 8, width // 8)).astype(np.float32), (width, height))
    image = image + cloud * (0.4 + 0.05 * texture)
    return np.clip(image * 255, 0, 255).astype(np.uint8), horizon


def _error_px(skyline, horizon):
    return float(np.abs(skyline.rows - horizon[skyline.columns.astype(int)]).mean())


@pytest.mark.parametrize("seed, cloud_above_px", [(20261213, 60.0), (20261213, 120.0), (2, 60.0), (1, 120.0),
                                                  (3, 120.0)])
def test_a_cloud_edge_with_the_rougher_side_above_is_no_horizon(seed, cloud_above_px):
    """Without a prior: the cloud's edge has the textured cloud above it and smooth sky
    below, a sea horizon smooth sky above and rougher sea below; lines of the cloud's kind
    go (every one of these was read on the cloud, 60-120 px off, before)."""
    spec = load_camera("ir-640x480-7.5mm")
    truth = Camera.from_pose(spec, 60.0, 5.0, 30.0, camera_attitude(0.0, -2.0, 2.5))
    image, horizon = _cloudy_sea(truth, cloud_above_px, np.random.default_rng(seed))
    assert _error_px(sea_horizon(image), horizon) < BAND_MAE_PX


# seeds where the sea method alone ends on a wave line 150-180 px below the horizon (the
# ranker, trained without such clouds, holds the strong edge above it against the horizon)
@pytest.mark.parametrize("seed", [1, 3])
def test_band_from_dip_and_attitude_limits_keeps_the_horizon(seed):
    cloud_above_px = 60.0
    spec = load_camera("ir-640x480-7.5mm")
    truth = Camera.from_pose(spec, 60.0, 5.0, 30.0, camera_attitude(0.0, -2.0, 2.5))
    image, horizon = _cloudy_sea(truth, cloud_above_px, np.random.default_rng(seed))
    alone = sea_horizon(image)
    assert _error_px(alone, horizon) > 50.0
    # the gimbal says pitch -1.5, roll 2: within 3 deg of that
    nominal = truth.with_attitude(camera_attitude(0.0, -1.5, 2.0))
    band = horizon_band_rows(nominal, 3.0, 3.0)
    assert np.all((band[0] <= horizon) & (horizon <= band[1]))
    found = sea_horizon(image, band=band)
    assert _error_px(found, horizon) < BAND_MAE_PX


def test_band_is_the_envelope_of_the_limits():
    spec = load_camera("ir-640x480-7.5mm")
    camera = Camera.from_pose(spec, 60.0, 5.0, 30.0, camera_attitude(0.0, -1.0, 0.0))
    low, high = horizon_band_rows(camera, 2.0, 0.0)
    columns = np.arange(spec.intrinsics.width, dtype=float)
    up = predicted_horizon_rows(camera.with_attitude(camera_attitude(0.0, 1.0, 0.0)), columns)
    down = predicted_horizon_rows(camera.with_attitude(camera_attitude(0.0, -3.0, 0.0)), columns)
    # looking up moves the horizon down in the image: the band runs from -3 to +1 deg
    np.testing.assert_allclose(low, down, atol=1e-9)
    np.testing.assert_allclose(high, up, atol=1e-9)
    pixel_deg = np.degrees(spec.intrinsics.pixel_angle_rad())
    assert np.median(high - low) == pytest.approx(4.0 / pixel_deg, rel=0.02)
