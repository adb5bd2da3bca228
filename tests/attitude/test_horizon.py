"""The skyline / sea-horizon detector (thesis 3.2.2 and the sea method), the skyline CSV
reader, and roll and pitch from a bare sea horizon.

Truths: images drawn here with a known boundary curve (exact pixel coverage), a photo
rendered by seacam.sim from the real Tromso DEM with its exact skyline, and sea horizons
projected by seacam.geometry.Camera.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from seacam.attitude.skyline import (
    DetectedSkyline,
    SkylineDetectConfig,
    detect_skyline,
    read_skyline_csv,
    threshold_skyline,
)
from seacam.attitude.skyline.image import to_grey
from seacam.attitude.estimator.sea_horizon import predicted_horizon_rows, sea_horizon_attitude
from seacam.attitude.skyline.sea import sea_horizon
from seacam.errors import BadInputError
from seacam.geometry import Camera, camera_attitude, load_camera

SUBPIXEL_MAE_PX = 0.2      # terrain step 0.5 of full scale, 2 grey levels noise
SUBPIXEL_BIAS_PX = 0.06
SEA_MAE_PX = 0.35          # measured 0.06-0.30 px (the half-level edge is noisier than a peak)
ATT_EXACT_DEG = 1e-6
ATT_NOISY_DEG = 0.01
RENDERED_SEA_MAE_PX = 0.5  # hazy sea brightening up to the horizon pulls the edge ~0.4 px down
RENDERED_SEA_ATOL_DEG = 0.015  # 0.4 px of 0.023 deg, the thesis's pitch precision
DETECTED_ROLL_DEG = 0.05   # 0.3 px over the 640 px width is 0.03 deg


def render_terrain(width, height, curve, rng, noise=2.0, blur=0.8, texture=12.0):
    """Sky (bright gradient) above ``curve(x)`` rows, textured dark terrain below, uint8.

    Pixel row r covers [r - 0.5, r + 0.5]; its sky fraction is the exact coverage."""
    x = np.arange(width)
    boundary = curve(x)
    r = np.arange(height)[:, None]
    sky_fraction = np.clip(boundary[None, :] - (r - 0.5), 0.0, 1.0)
    sky = 170.0 + 40.0 * r / height
    texture_map = cv2.resize(rng.normal(0, 1, (height // 8 + 2, width // 8 + 2)).astype(np.float32),
                             (width, height), interpolation=cv2.INTER_CUBIC)
    ground = 60.0 + texture * texture_map
    image = sky_fraction * sky + (1.0 - sky_fraction) * ground
    image = cv2.GaussianBlur(image.astype(np.float32), (0, 0), blur) + rng.normal(0, noise, image.shape)
    return np.clip(np.round(image), 0, 255).astype(np.uint8)


def _wave_fade(rows, boundary):
    """Wave contrast grows from 0 at the horizon (waves there are far and sub-pixel) to full
    20 rows below it."""
    return np.clip((rows - boundary[None, :]) / 20.0, 0.0, 1.0)


def render_sea(width, height, curve, rng, noise=0.01, invert=False):
    """A thermal-looking sea horizon: the sky brightens smoothly down to ``curve(x)``, a
    brighter sea with horizontal wave streaks below (``invert``: a bright daylight sky)."""
    x = np.arange(width)
    boundary = curve(x)
    r = np.arange(height)[:, None]
    sky_fraction = np.clip(boundary[None, :] - (r - 0.5), 0.0, 1.0)
    t = np.clip(r / np.maximum(boundary[None, :], 1.0), 0.0, 1.0)
    sky = 0.35 + 0.2 * t ** 2
    waves = cv2.resize(rng.normal(0, 1, (height // 4 + 2, width // 32 + 2)).astype(np.float32),
                       (width, height), interpolation=cv2.INTER_CUBIC)
    image = sky_fraction * sky + (1.0 - sky_fraction) * (0.62 + 0.04 * waves * _wave_fade(r, boundary))
    if invert:
        image = 1.0 - image
    image = cv2.GaussianBlur(image.astype(np.float32), (0, 0), 0.8) + rng.normal(0, noise, image.shape)
    return np.clip(np.round(image * 255), 0, 255).astype(np.uint8)


def wavy(width, height):
    return lambda x: (height * 0.4 + height * 0.06 * np.sin(2 * np.pi * x / width * 1.5)
                      + height * 0.02 * np.sin(2 * np.pi * x / width * 5.3))


# ------------------------------------------------------------------- thesis method
def test_threshold_method_recovers_a_known_skyline_to_subpixel(rng):
    width, height = 640, 480
    curve = wavy(width, height)
    skyline = threshold_skyline(render_terrain(width, height, curve, rng))
    error = skyline.rows - curve(skyline.columns)
    assert skyline.method == "threshold"
    assert np.array_equal(skyline.columns, np.arange(width))
    assert np.abs(error).mean() < SUBPIXEL_MAE_PX
    assert abs(error.mean()) < SUBPIXEL_BIAS_PX
    assert np.all((skyline.confidence >= 0) & (skyline.confidence <= 1))


def test_threshold_method_on_16_megapixels_coarse_to_fine(rng):
    """4608 x 3464: located on a 4x downscaled copy, refined at full resolution."""
    width, height = 4608, 3464
    curve = wavy(width, height)
    image = render_terrain(width, height, curve, rng)
    skyline = threshold_skyline(image)
    error = skyline.rows - curve(skyline.columns)
    assert skyline.columns.size == width
    assert np.abs(error).mean() < SUBPIXEL_MAE_PX
    assert abs(error.mean()) < SUBPIXEL_BIAS_PX
    assert np.percentile(np.abs(error), 99) < 1.0


def test_same_rows_from_grey_colour_uint16_and_float(rng):
    width, height = 320, 240
    image = render_terrain(width, height, wavy(width, height), rng)
    reference = threshold_skyline(image).rows
    variants = [cv2.cvtColor(image, cv2.COLOR_GRAY2BGR), cv2.cvtColor(image, cv2.COLOR_GRAY2BGRA),
                image.astype(np.uint16) * 257, image.astype(np.float32) / 255.0]
    for variant in variants:
        np.testing.assert_allclose(threshold_skyline(variant).rows, reference, atol=1e-3)


def test_outliers_are_removed_and_filled_with_zero_confidence(rng):
    width, height = 400, 300
    curve = lambda x: 120.0 + 0.05 * x
    image = render_terrain(width, height, curve, rng)
    image[40:46, 200:203] = 20  # a bird in the sky: the first step from the top in a few columns
    skyline = threshold_skyline(image)
    bird = slice(200, 203)
    assert np.all(np.abs(skyline.rows[bird] - curve(skyline.columns[bird])) < 1.0)
    assert np.all(skyline.confidence[bird] == 0.0)
    assert skyline.quality < 1.0


def test_manual_threshold_overrides_otsu(rng):
    width, height = 320, 240
    curve = wavy(width, height)
    image = render_terrain(width, height, curve, rng)
    manual = threshold_skyline(image, SkylineDetectConfig(method="threshold", threshold=0.05))
    assert np.abs(manual.rows - curve(manual.columns)).mean() < SUBPIXEL_MAE_PX
    with pytest.raises(BadInputError, match="no skyline found in x.png"):
        threshold_skyline(image, SkylineDetectConfig(method="threshold", threshold=5.0), where="x.png")


@pytest.mark.parametrize("method", ["auto", "threshold", "sea"])
@pytest.mark.parametrize("kind", ["uniform", "noise"])
def test_no_skyline_in_uniform_or_noise_image(method, kind, rng):
    image = (np.full((240, 320), 90, np.uint8) if kind == "uniform"
             else np.clip(rng.normal(128, 25, (240, 320)), 0, 255).astype(np.uint8))
    with pytest.raises(BadInputError, match="no skyline found in blank.png"):
        detect_skyline(image, SkylineDetectConfig(method=method), where="blank.png")


def test_bad_image_arrays_and_config():
    with pytest.raises(BadInputError, match="shape"):
        to_grey(np.zeros((4, 5, 6, 7)))
    with pytest.raises(BadInputError, match="16 x 16"):
        to_grey(np.zeros((8, 8)))
    with pytest.raises(BadInputError, match="NaN"):
        to_grey(np.full((32, 32), np.nan, np.float32))
    with pytest.raises(BadInputError, match="method"):
        SkylineDetectConfig(method="magic")
    with pytest.raises(BadInputError, match="threshold"):
        SkylineDetectConfig(threshold=-1.0)


# -------------------------------------------------------------------- a rendered photo
def test_rendered_photo_of_real_dem_skyline_and_auto_picks_threshold(real_data, rng):
    """seacam.sim's photo of the Tromso mountains (haze, noise, blur), its exact skyline."""
    from seacam.terrain import read_dsm
    from seacam.sim.skyline import render_skyline_photo

    dsm = read_dsm(real_data("dem", "N69E018.hgt"))
    camera = Camera.from_pose(load_camera("flir-cm3-kowa-8.5mm"), 69.5919, 18.8214, 100.0,
                              camera_attitude(200.0, 1.0, 0.5))
    photo = render_skyline_photo(dsm, camera, rng=rng)
    truth = photo.skyline_rows
    inside = np.isfinite(truth)
    assert inside.mean() > 0.9
    skyline = detect_skyline(photo.image)
    assert skyline.method == "threshold"   # a terrain skyline, not a straight sea line
    error = skyline.rows[inside] - truth[inside]
    assert np.abs(error).mean() < SUBPIXEL_MAE_PX
    assert np.percentile(np.abs(error), 99) < 1.0


# ---------------------------------------------------------------------- sea method
@pytest.mark.parametrize("invert", [False, True])
@pytest.mark.parametrize("size, slope_deg", [((384, 288), 3.0), ((640, 480), -8.0), ((1920, 1080), 0.7)])
def test_sea_method_recovers_a_tilted_horizon(size, slope_deg, invert, rng):
    width, height = size
    slope = np.tan(np.radians(slope_deg))
    curve = lambda x: 0.45 * height + slope * (x - (width - 1) / 2) + 3e-6 * (x - width / 2) ** 2
    image = render_sea(width, height, curve, rng, invert=invert)
    skyline = sea_horizon(image)
    assert skyline.method == "sea" and skyline.quality > 0.5
    assert np.abs(skyline.rows - curve(skyline.columns)).mean() < SEA_MAE_PX
    assert detect_skyline(image, SkylineDetectConfig(method="auto")).rows.shape == (width,)


def test_auto_picks_sea_where_the_thesis_method_locks_onto_waves(rng):
    """Strong bright streaks below a weak horizon: the first big step is a wave."""
    width, height = 384, 288
    curve = lambda x: 100.0 + 0.02 * x
    image = render_sea(width, height, curve, rng).astype(np.float32)
    rows = np.arange(height)[:, None]
    for centre in (140, 175, 215):
        image += 60.0 * np.exp(-0.5 * ((rows - centre - 0.02 * np.arange(width)) / 2.0) ** 2)
    image = np.clip(image, 0, 255).astype(np.uint8)
    thesis = threshold_skyline(image)
    assert np.median(thesis.rows - curve(thesis.columns)) > 3.0  # the thesis method fails here
    auto = detect_skyline(image)
    assert auto.method == "sea"
    assert np.abs(auto.rows - curve(auto.columns)).mean() < 1.0


# ---------------------------------------------------------------------------- CSV
def test_read_skyline_csv_with_and_without_header(tmp_path):
    plain = tmp_path / "plain.csv"
    plain.write_text("10,100.5\n0,99.25\n20,101\n")
    skyline = read_skyline_csv(plain, image_size=(640, 480))
    assert np.array_equal(skyline.columns, [0, 10, 20])       # sorted by column
    assert np.array_equal(skyline.rows, [99.25, 100.5, 101.0])
    assert np.array_equal(skyline.confidence, [1, 1, 1]) and skyline.method == "csv"
    table = tmp_path / "table.csv"
    table.write_text("file,column,row,confidence\na.png,0,10,0.5\na.png,1,11,1\n")
    skyline = read_skyline_csv(table)
    assert np.array_equal(skyline.confidence, [0.5, 1.0])


@pytest.mark.parametrize("text, message", [
    ("0,10\n1,abc\n", r"bad.csv:2: row: 'abc' is not a number"),
    ("0,10\n700,11\n", r"bad.csv:2: column: outside the image \(0..639\), got 700"),
    ("0,10\n", r"needs at least 2 points, got 1"),
    ("0,10\n0,11\n", r"repeated column 0"),
    ("0,10\n1,nan\n", r"bad.csv:2: row: must be finite"),
    ("column,row\n0,10\n1\n", r"bad.csv:3: skyline: expected 2 fields, got 1"),
    ("file,column,row,confidence\na,0,1,1\nb,1,2,1\n", r"holds 2 files"),
    ("0,10,2\n1,11,1\n", r"confidence: must be in \[0, 1\]"),
])
def test_read_skyline_csv_rejects_bad_files_naming_file_and_line(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(BadInputError, match=message):
        read_skyline_csv(path, image_size=(640, 480))


def test_read_skyline_csv_missing_file(tmp_path):
    with pytest.raises(BadInputError, match="cannot read"):
        read_skyline_csv(tmp_path / "none.csv")


# ------------------------------------------------------ roll and pitch from the sea
@pytest.fixture(scope="module")
def lumix():
    return load_camera("lumix-gf6-45mm")


def horizon_skyline(camera, every_px=4.0, noise_px=0.0, rng=None):
    columns = np.arange(0.0, camera.intrinsics.width, every_px)
    rows = predicted_horizon_rows(camera, columns)
    keep = np.isfinite(rows)
    rows = rows[keep] + (rng.normal(0, noise_px, keep.sum()) if noise_px else 0.0)
    return DetectedSkyline(columns[keep], rows, np.ones(keep.sum()), "test")


@pytest.mark.parametrize("roll, pitch", [(2.0, -1.0), (-3.5, 0.4), (0.0, 0.0), (7.0, -3.0)])
def test_sea_horizon_attitude_exact(lumix, roll, pitch):
    truth = Camera.from_pose(lumix, 63.5, 9.5, 100.0, camera_attitude(77.0, pitch, roll))
    start = Camera.from_pose(lumix, 63.5, 9.5, 100.0, camera_attitude(0.0, 0.0, 0.0))
    # yaw of a bare sea horizon is unobservable: fitting at yaw 0 gives the same roll/pitch
    roll_fit, pitch_fit, residual = sea_horizon_attitude(horizon_skyline(truth), start, yaw_deg=0.0)
    assert abs(roll_fit - roll) < ATT_EXACT_DEG and abs(pitch_fit - pitch) < ATT_EXACT_DEG
    assert residual < 1e-5


@pytest.mark.parametrize("axis", ["roll", "pitch"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_sea_horizon_attitude_signs(lumix, axis, sign):
    """Roll positive: the image's right side goes down, so the horizon rises to the right;
    pitch positive: the axis looks up, so the horizon moves down in the image."""
    angles = {"roll": 0.0, "pitch": 0.0}
    angles[axis] = 1.0 * sign
    truth = Camera.from_pose(lumix, 63.5, 9.5, 50.0, camera_attitude(0.0, angles["pitch"], angles["roll"]))
    level = Camera.from_pose(lumix, 63.5, 9.5, 50.0, camera_attitude(0.0, 0.0, 0.0))
    turned, flat = horizon_skyline(truth), horizon_skyline(level)
    if axis == "roll":
        assert np.sign(turned.rows[-1] - turned.rows[0]) == -sign
    else:
        assert np.sign(np.mean(turned.rows) - np.mean(flat.rows)) == sign
    roll_fit, pitch_fit, _ = sea_horizon_attitude(turned, level)
    fitted = {"roll": roll_fit, "pitch": pitch_fit}
    assert np.sign(fitted[axis]) == sign and abs(fitted[axis] - sign) < ATT_EXACT_DEG


def test_sea_horizon_attitude_with_noise(lumix, rng):
    truth = Camera.from_pose(lumix, 63.5, 9.5, 100.0, camera_attitude(0.0, -0.6, 1.2))
    skyline = horizon_skyline(truth, noise_px=0.5, rng=rng)
    roll, pitch, residual = sea_horizon_attitude(skyline, truth.with_attitude(camera_attitude(0, 0, 0)))
    assert abs(roll - 1.2) < ATT_NOISY_DEG and abs(pitch + 0.6) < ATT_NOISY_DEG
    assert 0.4 < residual < 0.6


def test_detected_sea_horizon_to_roll_and_pitch(rng):
    """Image -> sea detector -> attitude, on a horizon drawn from the camera model."""
    spec = load_camera("ir-640x480-7.5mm")
    truth = Camera.from_pose(spec, 60.0, 5.0, 30.0, camera_attitude(0.0, -2.0, 2.5))
    columns = np.arange(spec.intrinsics.width, dtype=float)
    rows = predicted_horizon_rows(truth, columns)
    image = render_sea(spec.intrinsics.width, spec.intrinsics.height,
                       lambda x: np.interp(x, columns, rows), rng)
    skyline = sea_horizon(image)
    roll, pitch, residual = sea_horizon_attitude(skyline, truth.with_attitude(camera_attitude(0, 0, 0)))
    pixel_deg = np.degrees(spec.intrinsics.pixel_angle_rad())   # 0.13 deg
    assert abs(roll - 2.5) < DETECTED_ROLL_DEG
    assert abs(pitch + 2.0) < 0.5 * pixel_deg
    assert residual < 0.5


def test_sea_horizon_attitude_bad_input(lumix):
    camera = Camera.from_pose(lumix, 63.5, 9.5, 100.0, camera_attitude(0, 0, 0))
    with pytest.raises(BadInputError, match="at least 2 points"):
        sea_horizon_attitude(DetectedSkyline(np.array([1.0]), np.array([2.0]), np.ones(1), "x"), camera)


def test_rendered_open_sea_photo_to_roll_and_pitch():
    """seacam.sim's photo of open sea (haze, noise, blur): auto picks the sea line and the
    fitted roll and pitch match the rendering camera's."""
    from seacam.terrain.dsm_generate import generate_dsm
    from seacam.geometry import crs_to_geodetic
    from seacam.sim.skyline import render_skyline_photo

    dsm = generate_dsm(200, 50.0, open_sea=True)
    lat, lon = (float(v) for v in crs_to_geodetic(*dsm.xy_of(100, 100), dsm.crs))
    spec = load_camera("flir-cm3-kowa-8.5mm")
    truth = Camera.from_pose(spec, lat, lon, 150.0, camera_attitude(40.0, -0.8, -1.5))
    photo = render_skyline_photo(dsm, truth, rng=np.random.default_rng(3))
    skyline = detect_skyline(photo.image)
    assert skyline.method == "sea"
    inside = np.isfinite(photo.skyline_rows)
    error = np.interp(np.flatnonzero(inside), skyline.columns, skyline.rows) - photo.skyline_rows[inside]
    assert np.abs(error).mean() < RENDERED_SEA_MAE_PX
    roll, pitch, residual = sea_horizon_attitude(skyline, truth.with_attitude(camera_attitude(0, 0, 0)))
    assert abs(roll + 1.5) < RENDERED_SEA_ATOL_DEG and abs(pitch + 0.8) < RENDERED_SEA_ATOL_DEG
    assert residual < 0.1
