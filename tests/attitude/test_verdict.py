"""The quality verdict of every attitude estimate (issue 9, item 4): "ok", "doubtful" or
"rejected" with its reason, from what the estimator knows.

Truths: photos of the real Tromso DEM rendered by seacam.sim (good fits: residuals
0.1-0.3 px), and the failure cases the issue lists made here: a photo looking 25 deg down
(the terrain above the frame, no sea horizon), hazy renders, the photo upside down, the
elements for 3000 m given for a photo taken at 100 m, the DSM of another place (Trondheim
for Tromso), and a photo of rooftops with no skyline at all.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from seacam.attitude.estimator.estimate import AttitudeGuess, EstimateConfig, estimate_attitude
from seacam.attitude.skyline import SkylineDetectConfig, detect_skyline
from seacam.errors import BadInputError
from seacam.geometry import camera_attitude, crs_to_geodetic, load_camera
from seacam.geometry.camera import Camera
from seacam.sim import SensorModel, SkylineRenderer, SkylineScene
from seacam.terrain import SkylineConfig, read_dsm, skyline_elements

LAT, LON, ALT = 69.5919, 18.8214, 100.0
SENSOR = SensorModel(noise_std=2.0, blur_sigma_px=1.0)
GOOD = [(200.0, 1.0, 0.5), (40.0, -0.5, -1.0), (123.0, 0.3, 2.0), (300.0, -2.0, 0.0), (160.0, 0.0, -3.0)]


@pytest.fixture(scope="module")
def scene(real_data):
    dsm = read_dsm(real_data("dem", "N69E018.hgt"))
    elements = skyline_elements(dsm, LAT, LON, ALT, SkylineConfig(n_lines=2000))
    return dsm, SkylineRenderer(dsm), elements, load_camera("flir-cm3-kowa-8.5mm")


def _photo(scene, attitude, renderer=None, seed=0):
    dsm, default, _, spec = scene
    camera = Camera.from_pose(spec, LAT, LON, ALT, camera_attitude(*attitude))
    return (renderer or default).render(camera, SENSOR, np.random.default_rng(seed)), camera


def _guess(attitude):
    """An IMU's roll and pitch, half a degree off."""
    return AttitudeGuess(attitude[2] - 0.5, attitude[1] + 0.5)


@pytest.mark.parametrize("attitude", GOOD)
def test_good_fits_are_ok(scene, attitude):
    _, _, elements, _ = scene
    photo, camera = _photo(scene, attitude)
    estimate = estimate_attitude(detect_skyline(photo.image), elements, camera, init=_guess(attitude))
    assert estimate.verdict == "ok" and estimate.verdict_reason == ""
    assert estimate.residual_px < 0.3
    assert estimate.as_row()["verdict"] == "ok"


def test_upside_down_photo_is_rejected(scene):
    _, _, elements, _ = scene
    photo, camera = _photo(scene, GOOD[0])
    estimate = estimate_attitude(detect_skyline(photo.image[::-1, ::-1].copy()), elements, camera,
                                 init=_guess(GOOD[0]))
    assert estimate.verdict == "rejected" and "--max-residual-px" in estimate.verdict_reason


def test_wrong_altitude_is_rejected(scene):
    dsm, _, _, _ = scene
    photo, camera = _photo(scene, GOOD[0])
    high = skyline_elements(dsm, LAT, LON, 3000.0, SkylineConfig(n_lines=2000))  # 3000 m for 100 m
    estimate = estimate_attitude(detect_skyline(photo.image), high, camera, init=_guess(GOOD[0]))
    assert estimate.verdict == "rejected" and "residual" in estimate.verdict_reason


def test_dsm_of_another_place_is_rejected(scene, real_data):
    photo, _ = _photo(scene, GOOD[0])
    other = read_dsm(real_data("dem", "N63E009.hgt"))  # Trondheimsfjorden
    x, y = other.xy_of(257, 177)
    assert other.heights_m[257, 177] == 0  # at sea
    lat, lon = (float(v) for v in crs_to_geodetic(x, y, other.crs))
    elements = skyline_elements(other, lat, lon, ALT, SkylineConfig(n_lines=2000))
    camera = Camera.from_pose(scene[3], lat, lon, ALT, camera_attitude(*GOOD[0]))
    estimate = estimate_attitude(detect_skyline(photo.image), elements, camera, init=_guess(GOOD[0]))
    assert estimate.verdict == "rejected" and "residual" in estimate.verdict_reason


@pytest.mark.parametrize("attitude", GOOD[:3])
def test_hazy_photos_are_not_ok(scene, attitude):
    """Haze of 0.25 / km: the far ridges fade into the sky and the thesis method follows
    nearer ones, residuals 4-40 px: a residual beyond what the DSM's errors allow, a yaw
    that is no longer unique, or (GOOD[2]: 6.7 px against the 6 px the DSM's cell allows,
    roll 0.27 deg off) a residual on a skyline whose contrast fades along it."""
    hazy = SkylineRenderer(scene[0], SkylineScene(haze_per_km=0.25))
    photo, camera = _photo(scene, attitude, hazy, seed=3)
    try:
        estimate = estimate_attitude(detect_skyline(photo.image), scene[2], camera, init=_guess(attitude))
    except BadInputError as error:  # a failed image (auto may take the faded far ridge for a sea line)
        assert "skyline" in str(error)
        return
    assert estimate.verdict in ("doubtful", "rejected")
    assert "residual" in estimate.verdict_reason or "yaw uniqueness" in estimate.verdict_reason


def test_the_sides_of_a_detected_skyline(scene):
    """What the detector measures for the verdict: the sky side is smooth (roughness ratio
    below 1, above 1.5 upside down) and a clear skyline is clear everywhere (contrast
    spread 0.6-0.9 here, 0.2-0.45 in haze of 0.25 / km)."""
    hazy = SkylineRenderer(scene[0], SkylineScene(haze_per_km=0.25))
    for attitude in GOOD[:3]:
        photo, _ = _photo(scene, attitude)
        clear = detect_skyline(photo.image, SkylineDetectConfig(method="threshold"))
        assert clear.sky_roughness_ratio < 0.6 and clear.contrast_spread > 0.6
        flipped = detect_skyline(photo.image[::-1, ::-1].copy(), SkylineDetectConfig(method="threshold"))
        assert flipped.sky_roughness_ratio > 2.0
        faded = detect_skyline(_photo(scene, attitude, hazy, seed=3)[0].image, SkylineDetectConfig(method="threshold"))
        assert faded.contrast_spread < 0.45
    csv_like = (clear.columns, clear.rows)
    estimate = estimate_attitude(csv_like, scene[2], _photo(scene, GOOD[2])[1], init=_guess(GOOD[2]))
    assert estimate.verdict == "ok"  # a skyline with no sides measured is judged without them


def test_looking_down_with_the_terrain_above_the_frame_is_rejected(scene):
    attitude = (300.0, -25.0, -4.0)
    photo, camera = _photo(scene, attitude)
    skyline = detect_skyline(photo.image)
    assert skyline.above_frame_fraction > 0.1  # the skyline is all above the frame; the fjord below looks like sky
    estimate = estimate_attitude(skyline, scene[2], camera, init=_guess(attitude))
    assert estimate.verdict == "rejected"
    assert "above the frame" in estimate.verdict_reason
    # the inequality alone rejects it: with a residual limit that lets everything through
    loose = EstimateConfig(max_residual_px=1e5, doubtful_residual_px=1e5, max_residual_ratio=0.0,
                           doubtful_residual_ratio=0.0)
    estimate = estimate_attitude(skyline, scene[2], camera, loose, init=_guess(attitude))
    assert estimate.verdict == "rejected" and "above the frame" in estimate.verdict_reason


def test_rooftops_without_a_skyline_are_rejected(scene, rng):
    """Roofs of every brightness filling the frame: no sky, no sea."""
    image = np.full((1536, 2048), 90, np.uint8)
    for _ in range(400):
        x0, y0 = rng.integers(0, 2048), rng.integers(0, 1536)
        w, h = rng.integers(60, 300), rng.integers(40, 200)
        roof = np.array([[x0, y0], [x0 + w, y0 + h // 5], [x0 + w, y0 + h], [x0, y0 + 4 * h // 5]])
        cv2.fillPoly(image, [roof], int(rng.integers(30, 220)))
    image = cv2.GaussianBlur(image, (0, 0), 1.0)
    attitude = (10.0, -20.0, -4.0)
    camera = Camera.from_pose(scene[3], LAT, LON, ALT, camera_attitude(*attitude))
    try:
        skyline = detect_skyline(image)
    except BadInputError as error:  # the detector may see it: also a failed image
        assert "no skyline" in str(error)
        return
    estimate = estimate_attitude(skyline, scene[2], camera, init=_guess(attitude))
    assert estimate.verdict == "rejected" and "residual" in estimate.verdict_reason


def test_few_points_and_narrow_skyline_are_doubtful(scene):
    """A good fit on the left 8 % of the width only (about 20 points)."""
    attitude = GOOD[0]
    photo, camera = _photo(scene, attitude)
    skyline = detect_skyline(photo.image)
    keep = skyline.columns < 0.08 * camera.intrinsics.width
    narrow = (skyline.columns[keep], skyline.rows[keep], skyline.confidence[keep])
    estimate = estimate_attitude(narrow, scene[2], camera, init=AttitudeGuess(0.5, 1.0, 200.0, yaw_known=True))
    assert estimate.verdict == "doubtful"
    assert "points used" in estimate.verdict_reason and "of the width" in estimate.verdict_reason


def test_weak_or_lost_yaw_on_land_is_doubtful(scene):
    """The same good fit, judged with a stricter uniqueness: kept but not unique enough,
    or declared unobservable on a skyline of land (on the open sea that is expected)."""
    attitude = GOOD[0]
    photo, camera = _photo(scene, attitude)
    skyline = detect_skyline(photo.image)
    kept = estimate_attitude(skyline, scene[2], camera, EstimateConfig(doubtful_yaw_uniqueness=0.9999),
                             init=_guess(attitude))
    assert kept.yaw_observable and kept.verdict == "doubtful" and "yaw uniqueness" in kept.verdict_reason
    lost = estimate_attitude(skyline, scene[2], camera, EstimateConfig(min_yaw_uniqueness=0.9999),
                             init=_guess(attitude))
    assert not lost.yaw_observable and lost.land_share > 0.5
    assert lost.verdict == "doubtful" and "yaw not unique" in lost.verdict_reason
