"""Skylines that leave the frame (issue 9, item 1): where the terrain rises above the top
edge over part of the width, those columns carry no skyline row but the inequality "the
skyline is above the frame"; the estimate must still succeed.

Truths: images drawn here with a known boundary curve that leaves the top edge, and photos
of the real Tromso DEM rendered by seacam.sim with a pitch that puts 10-60 % of the
skyline above the frame (the renderer's exact skyline, NaN above the frame).
"""

from __future__ import annotations


import numpy as np
import pytest

from seacam.attitude.estimator.estimate import AttitudeGuess, estimate_attitude
from seacam.attitude.skyline import detect_skyline, threshold_skyline
from seacam.geometry import CameraSpec, Distortion, Intrinsics, camera_attitude
from seacam.geometry.camera import Camera
from seacam.sim import SensorModel, SkylineRenderer
from seacam.terrain import SkylineConfig, read_dsm, skyline_elements

from test_horizon import render_terrain

LAT, LON, ALT = 69.5919, 18.8214, 100.0
# 2048 x 1536 px, 19.3 deg wide: 0.0095 deg per pixel (the table 3.1 camera has 0.0044)
SPEC = CameraSpec("test 2048x1536 f6000", Intrinsics(6000.0, 6000.0, 1023.5, 767.5, 2048, 1536),
                  Distortion(), "<test>")
ATTITUDE_DEG = 0.02          # the benchmark's sigmas: 0.003-0.02 deg
EDGE_PX = 3                  # columns next to where the skyline crosses the top edge
ROWS_MAE_PX = 0.3


def test_columns_above_the_frame_are_marked_not_followed(rng):
    """A drawn skyline that rises above the top edge over 40 % of the width: those columns
    are "above the frame", the others keep sub-pixel rows."""
    width, height = 1200, 600
    curve = lambda x: 150.0 - 260.0 * np.exp(-0.5 * ((x - 700.0) / 260.0) ** 2)
    truth = curve(np.arange(width, dtype=float))
    image = render_terrain(width, height, curve, rng)
    skyline = detect_skyline(image)
    assert skyline.method == "threshold"
    above = np.zeros(width, bool)
    above[skyline.above_frame_columns.astype(int)] = True
    truly = truth < -0.5
    assert 0.3 < truly.mean() < 0.5
    clear = np.abs(np.arange(width)[:, None] - np.flatnonzero(np.diff(truly))[None, :]).min(axis=1) > EDGE_PX
    assert np.array_equal(above[clear], truly[clear])
    inside = skyline.columns.astype(int)
    good = truth[inside] > 2.0  # away from the edge: the thesis method's rows
    assert np.abs(skyline.rows[good] - truth[inside][good]).mean() < ROWS_MAE_PX
    assert skyline.above_frame_fraction == pytest.approx(truly.mean(), abs=0.01)


def test_no_terrain_above_the_frame_marks_nothing(rng):
    width, height = 800, 400
    image = render_terrain(width, height, lambda x: 120.0 + 40.0 * np.sin(x / 90.0), rng)
    assert threshold_skyline(image).above_frame_columns.size == 0


@pytest.fixture(scope="module")
def tromso(real_data):
    dsm = read_dsm(real_data("dem", "N69E018.hgt"))
    elements = skyline_elements(dsm, LAT, LON, ALT, SkylineConfig(n_lines=4000))
    return SkylineRenderer(dsm), elements


def pitch_for_share(spec, elements, yaw_deg, roll_deg, share):
    """The pitch (deg) that puts ``share`` of the image columns' skyline above the frame
    (bisection on the projected skyline elements; share 0: the skyline just touches it)."""
    columns = np.arange(spec.intrinsics.width, dtype=float)

    def above_share(pitch_deg):
        camera = Camera.from_pose(spec, LAT, LON, ALT, camera_attitude(yaw_deg, pitch_deg, roll_deg))
        pixels = camera.project_directions(elements.directions_ned())
        pixels = pixels[np.isfinite(pixels).all(axis=1)]
        pixels = pixels[(pixels[:, 0] > -50) & (pixels[:, 0] < columns[-1] + 50)]
        order = np.argsort(pixels[:, 0])
        rows = np.interp(columns, pixels[order, 0], pixels[order, 1])
        return float(np.mean(rows < -0.5))

    low, high = -20.0, 10.0  # more share above the frame the lower the camera looks
    for _ in range(40):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if above_share(mid) > share else (low, mid)
    return 0.5 * (low + high)


@pytest.mark.parametrize("yaw_deg, roll_deg, share", [
    (222.0, 0.5, 0.1), (222.0, -0.7, 0.35), (70.0, 1.0, 0.5), (70.0, -0.4, 0.25), (185.0, 0.3, 0.6),
])
def test_estimate_with_the_skyline_partly_above_the_frame(tromso, yaw_deg, roll_deg, share):
    renderer, elements = tromso
    pitch_deg = pitch_for_share(SPEC, elements, yaw_deg, roll_deg, share)
    camera = Camera.from_pose(SPEC, LAT, LON, ALT, camera_attitude(yaw_deg, pitch_deg, roll_deg))
    photo = renderer.render(camera, SensorModel(noise_std=2.0, blur_sigma_px=1.0),
                            np.random.default_rng(int(yaw_deg * 10)))
    skyline = detect_skyline(photo.image)
    assert skyline.method == "threshold"
    truth = photo.skyline_rows  # NaN above the frame
    assert np.mean(np.isnan(truth)) == pytest.approx(share, abs=0.05)
    # the columns marked above the frame are above it in the truth (or within 1.5 px)
    marked = truth[skyline.above_frame_columns.astype(int)]
    assert np.all(np.isnan(marked) | (marked < 1.5))
    at_top = np.isnan(truth) | (truth < 1.5)
    assert np.mean(np.isnan(truth)) - 0.01 < skyline.above_frame_fraction < np.mean(at_top) + 0.01
    # an IMU's roll and pitch to start from, 0.5-1 deg off
    guess = AttitudeGuess(roll_deg + 0.8, pitch_deg - 0.6)
    estimate = estimate_attitude(skyline, elements, camera, init=guess)
    assert estimate.yaw_observable
    yaw_error = (estimate.yaw_deg - yaw_deg + 180.0) % 360.0 - 180.0
    errors = (estimate.roll_deg - roll_deg, estimate.pitch_deg - pitch_deg, yaw_error)
    assert max(abs(e) for e in errors) < ATTITUDE_DEG, errors
    assert estimate.residual_px < 0.5
    assert estimate.verdict == "ok", estimate.verdict_reason
