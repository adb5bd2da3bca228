"""``--method auto`` on the easiest photos (issue 9, item 2): a sharp skyline of black
terrain under a white sky that touches or leaves the top edge must be read as a skyline,
never as a straight sea horizon.

Truth: photos of the real Tromso DEM rendered by seacam.sim in a stark scene (no haze,
black terrain and sea, white sky) with a roll that lifts one end of the skyline to the top
edge, and a pitch that puts 0 %, 2 % or 45 % of its width above the frame.
"""

from __future__ import annotations

import numpy as np
import pytest

from seacam.attitude.skyline import SkylineDetectConfig, detect_skyline
from seacam.geometry import camera_attitude, load_camera
from seacam.geometry.camera import Camera
from seacam.sim import SensorModel, SkylineRenderer, SkylineScene
from seacam.terrain import SkylineConfig, read_dsm, skyline_elements

from test_above_frame import pitch_for_share

LAT, LON, ALT = 69.5919, 18.8214, 100.0
STARK = SkylineScene(haze_per_km=0.0, shading=0.0, texture=0.02, terrain_brightness=0.04,
                     sky_horizon_brightness=0.97, sky_zenith_brightness=0.93, sea_brightness=0.05)
ROWS_MEDIAN_PX = 0.3


@pytest.fixture(scope="module")
def stark_tromso(real_data):
    dsm = read_dsm(real_data("dem", "N69E018.hgt"))
    elements = skyline_elements(dsm, LAT, LON, ALT, SkylineConfig(n_lines=2000))
    return SkylineRenderer(dsm, STARK), elements, load_camera("flir-cm3-kowa-8.5mm")


# yaws where the sea method finds a line with ranker probability 0.25-0.99 in these photos
@pytest.mark.parametrize("yaw_deg", [20.0, 140.0, 220.0, 300.0, 340.0])
@pytest.mark.parametrize("roll_deg, share", [(6.0, 0.0), (-6.0, 0.02), (3.0, 0.45)])
def test_auto_reads_a_stark_mountain_skyline_touching_the_top(stark_tromso, yaw_deg, roll_deg, share):
    renderer, elements, spec = stark_tromso
    pitch_deg = pitch_for_share(spec, elements, yaw_deg, roll_deg, share)
    camera = Camera.from_pose(spec, LAT, LON, ALT, camera_attitude(yaw_deg, pitch_deg, roll_deg))
    photo = renderer.render(camera, SensorModel(noise_std=2.0, blur_sigma_px=0.8),
                            np.random.default_rng(int(yaw_deg)))
    truth = photo.skyline_rows
    assert np.nanmin(truth) < 3.0  # the skyline reaches the top edge
    skyline = detect_skyline(photo.image, SkylineDetectConfig(method="auto"))
    assert skyline.method == "threshold"
    columns = skyline.columns.astype(int)
    inside = np.isfinite(truth[columns])
    assert inside.mean() > 0.98
    assert np.median(np.abs(skyline.rows[inside] - truth[columns][inside])) < ROWS_MEDIAN_PX
