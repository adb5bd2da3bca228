"""The skyline attitude estimator (thesis 3.2.3-3.2.4) against exact synthetic skylines.

The "detected" skylines here are the truth: the skyline elements of a much denser set of
profiles (36,000 instead of 2,000) projected with the true camera and interpolated at
every image column, so the estimator sees the same terrain sampled elsewhere than its
own elements, as with a real image.
"""

from __future__ import annotations

import math

import affine
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seacam.terrain import Dsm, read_dsm
from seacam.attitude.estimator.estimate import (
    AttitudeEstimator,
    AttitudeGuess,
    EstimateConfig,
    e_skyline,
    estimate_attitude,
    estimate_sequence,
    synthetic_skyline,
)
from seacam.terrain.skyline_elements import SkylineConfig, skyline_elements
from seacam.attitude.estimator.yaw_search import PreparedElements, project_w
from seacam.errors import BadInputError
from seacam.geometry import Distortion, camera_attitude, load_camera
from seacam.geometry.camera import Camera

ATOL_DEG = 0.005          # exact data: "well under 0.01 deg"
NOISY_ATOL_DEG = 0.02     # 1 px noise and outliers on a 16 MP image
ATOL_PX = 1e-6
# At sea in Balsfjorden south of Tromso, 100 m up, mountains to 1,100 m all around.
LAT, LON, ALT = 69.5919, 18.8214, 100.0


@pytest.fixture(scope="module")
def tromso(real_data):
    dsm = read_dsm(real_data("dem", "N69E018.hgt"))
    elements = skyline_elements(dsm, LAT, LON, ALT, SkylineConfig(n_lines=2000))
    dense = skyline_elements(dsm, LAT, LON, ALT, SkylineConfig(n_lines=36000))
    return dsm, elements, dense


@pytest.fixture(scope="module")
def spec():
    return load_camera("lumix-gf6-45mm")


def true_skyline(spec, dense, yaw_deg, pitch_deg, roll_deg):
    """Rows of the true skyline at every column the terrain's skyline crosses the image."""
    camera = Camera.from_pose(spec, LAT, LON, ALT, camera_attitude(yaw_deg, pitch_deg, roll_deg))
    pixels = synthetic_skyline(dense, camera)
    columns = np.arange(spec.intrinsics.width, dtype=float)
    inside = (columns >= pixels[0, 0]) & (columns <= pixels[-1, 0])
    return camera, columns[inside], np.interp(columns[inside], pixels[:, 0], pixels[:, 1])


def errors_deg(estimate, yaw_deg, pitch_deg, roll_deg):
    yaw_error = (estimate.yaw_deg - yaw_deg + 180.0) % 360.0 - 180.0
    return abs(estimate.roll_deg - roll_deg), abs(estimate.pitch_deg - pitch_deg), abs(yaw_error)


@pytest.mark.parametrize("attitude", [(200.0, 1.0, 0.5), (40.0, -0.5, -1.0), (123.4, 0.3, 2.0)])
def test_exact_recovery_global_search_real_dem(tromso, spec, attitude):
    _, elements, dense = tromso
    camera, columns, rows = true_skyline(spec, dense, *attitude)
    estimate = estimate_attitude((columns, rows), elements, camera)
    assert estimate.mode == "global"
    assert estimate.yaw_observable and estimate.yaw_uniqueness > 0.9
    assert max(errors_deg(estimate, *attitude)) < ATOL_DEG
    assert estimate.residual_px < 0.05
    assert estimate.n_points > 100  # ~111 of the 2000 profiles in a 20 deg field of view


@pytest.mark.parametrize("axis", ["roll", "pitch", "yaw"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_sign_of_every_angle(tromso, spec, axis, sign):
    """A positive roll / pitch / yaw of the true camera gives a positive estimate."""
    _, elements, dense = tromso
    truth = {"yaw": 0.0, "pitch": 0.0, "roll": 0.0}
    truth[axis] = 1.5 * sign
    attitude = (truth["yaw"] % 360.0, truth["pitch"], truth["roll"])
    camera, columns, rows = true_skyline(spec, dense, *attitude)
    estimate = estimate_attitude((columns, rows), elements, camera)
    signed = {"roll": estimate.roll_deg, "pitch": estimate.pitch_deg,
              "yaw": (estimate.yaw_deg + 180.0) % 360.0 - 180.0}
    assert np.sign(signed[axis]) == sign
    assert abs(signed[axis] - 1.5 * sign) < ATOL_DEG


def test_tracking_starts_from_previous_estimate(tromso, spec):
    _, elements, dense = tromso
    poses = [(150.0, 0.5, 0.2), (150.4, 0.7, 0.1), (150.9, 0.6, -0.1), (151.2, 0.4, 0.0)]
    skylines = [true_skyline(spec, dense, *pose)[1:] for pose in poses]
    camera = true_skyline(spec, dense, *poses[0])[0]
    results = estimate_sequence(skylines, elements, camera)
    assert [r.mode for r in results] == ["global", "tracking", "tracking", "tracking"]
    for result, pose in zip(results, poses):
        assert max(errors_deg(result, *pose)) < ATOL_DEG


def test_tracking_from_a_wrong_yaw_reacquires_globally(tromso, spec):
    _, elements, dense = tromso
    camera, columns, rows = true_skyline(spec, dense, 300.0, 0.0, 0.0)
    estimate = estimate_attitude((columns, rows), elements, camera, init=AttitudeGuess(0.0, 0.0, 250.0))
    assert estimate.mode == "global"
    assert max(errors_deg(estimate, 300.0, 0.0, 0.0)) < ATOL_DEG


def test_known_yaw_is_held(tromso, spec):
    _, elements, dense = tromso
    camera, columns, rows = true_skyline(spec, dense, 75.0, -0.8, 0.6)
    estimate = estimate_attitude((columns, rows), elements, camera,
                                 init=AttitudeGuess(0.0, 0.0, 75.0, yaw_known=True))
    assert estimate.mode == "known-yaw" and estimate.yaw_deg == pytest.approx(75.0, abs=1e-9)
    assert max(errors_deg(estimate, 75.0, -0.8, 0.6)) < ATOL_DEG


def test_noise_and_outliers(tromso, spec, rng):
    """1 px noise on every column and 3% gross outliers (e.g. a bird, a mast)."""
    _, elements, dense = tromso
    attitude = (222.0, 0.8, -0.7)
    camera, columns, rows = true_skyline(spec, dense, *attitude)
    noisy = rows + rng.normal(0.0, 1.0, rows.size)
    bad = rng.random(rows.size) < 0.03
    noisy[bad] += rng.uniform(-300.0, 300.0, bad.sum())
    estimate = estimate_attitude((columns, noisy), elements, camera)
    assert max(errors_deg(estimate, *attitude)) < NOISY_ATOL_DEG


def test_open_sea_yaw_unobservable_roll_pitch_right(spec, rng):
    """A flat DSM at 0 m: only the sea horizon. Yaw is flagged, roll and pitch still fit."""
    heights = np.zeros((200, 200), np.float32)
    transform = affine.Affine(100.0, 0.0, 632000.0, 0.0, -100.0, 7738000.0)
    dsm = Dsm(heights, transform, "EPSG:25833", "flat sea")
    lat, lon = 69.63, 18.65  # inside the grid
    elements = skyline_elements(dsm, lat, lon, 50.0, SkylineConfig(n_lines=2000))
    assert elements.is_sea_horizon.all()
    camera = Camera.from_pose(spec, lat, lon, 50.0, camera_attitude(33.0, 0.4, -1.2))
    horizon = camera.horizon_pixels(36000)
    columns = np.arange(spec.intrinsics.width, dtype=float)
    rows = np.interp(columns, horizon[:, 0], horizon[:, 1]) + rng.normal(0.0, 0.5, columns.size)
    estimate = estimate_attitude((columns, rows), elements, camera)
    assert not estimate.yaw_observable
    assert math.isnan(estimate.yaw_deg)
    assert estimate.yaw_uniqueness < EstimateConfig().min_yaw_uniqueness
    assert abs(estimate.roll_deg + 1.2) < ATOL_DEG and abs(estimate.pitch_deg - 0.4) < ATOL_DEG
    assert estimate.as_row()["yaw_deg"] is None
    assert estimate.verdict == "ok" and estimate.land_share == 0.0  # yaw lost at sea is expected


def test_no_skyline_is_bad_input(tromso, spec):
    _, elements, _ = tromso
    camera = Camera.from_pose(spec, LAT, LON, ALT, camera_attitude(0.0, 0.0, 0.0))
    with pytest.raises(BadInputError, match="no skyline found"):
        estimate_attitude((np.arange(5.0), np.full(5, 100.0)), elements, camera)
    with pytest.raises(BadInputError, match="no skyline found"):
        estimate_attitude((np.arange(100.0), np.full(100, np.nan)), elements, camera)


def test_synthetic_skyline_and_e_skyline(tromso, spec):
    """Points of the synthetic skyline lie in the image; a skyline shifted down by 3 px is
    3 px from it (e_skyline is a mean vertical distance)."""
    _, elements, _ = tromso
    camera = Camera.from_pose(spec, LAT, LON, ALT, camera_attitude(200.0, 1.0, 0.0))
    pixels = synthetic_skyline(elements, camera)
    assert len(pixels) > 100 and spec.intrinsics.contains(pixels).all()
    assert np.all(np.diff(pixels[:, 0]) >= 0)
    # e_skyline is the mean vertical gap; the truths are geometric, not its formula:
    # the same curve shifted by 3 px is 3 px away, and between two lines crossing at
    # column u0 with slopes differing by c the mean gap over 0..W is the integral
    # c (u0^2 + (W - u0)^2) / (2 W)
    width = spec.intrinsics.width
    columns = np.arange(width, dtype=float)
    error, n = e_skyline((pixels[:, 0], pixels[:, 1] + 3.0), pixels, width, max_gap_px=width)
    # the table lies on integer columns: the two end points fall just outside it
    assert error == pytest.approx(3.0, abs=0.005) and n == len(pixels) - 2
    c, u0 = 0.01, 1000.0
    line = 1500.0 + 0.004 * columns
    dense = np.column_stack([columns, line + c * (columns - u0)])
    error, n = e_skyline((columns, line), dense, width)
    w = width - 1.0
    assert error == pytest.approx(c * (u0 ** 2 + (w - u0) ** 2) / (2 * w), rel=2e-3) and n == width
    # a sparse detected skyline is linear between its points: a V of three points, the
    # synthetic points on the straight chord 10 px above its apex, halfway 5 px
    vee = (np.array([0.0, 1000.0, 2000.0]), np.array([500.0, 510.0, 500.0]))
    chord = np.array([[500.0, 500.0], [1000.0, 500.0], [1500.0, 500.0]])
    error, n = e_skyline(vee, chord, width, max_gap_px=2000.0)
    assert error == pytest.approx((5.0 + 10.0 + 5.0) / 3.0, abs=1e-9) and n == 3
    # wider gaps than max_gap_px are not bridged
    assert e_skyline(vee, chord, width, max_gap_px=999.0) == (pytest.approx(float("nan"), nan_ok=True), 0)


@settings(max_examples=25, deadline=None)
@given(yaw=st.floats(0.0, 360.0), pitch=st.floats(-20.0, 20.0), roll=st.floats(-30.0, 30.0),
       k1=st.floats(-0.2, 0.2))
def test_batch_projection_matches_camera(yaw, pitch, roll, k1):
    """The search's vectorised projection is the Camera model's (eqs. 3.2, 3.7)."""
    spec = load_camera("flir-cm3-kowa-8.5mm")
    from dataclasses import replace

    spec = replace(spec, distortion=Distortion(k1=k1, k2=0.01, p1=1e-4, p2=-2e-4))
    camera = Camera.from_pose(spec, LAT, LON, ALT, camera_attitude(yaw, pitch, roll))
    rng = np.random.default_rng(1)
    directions = camera.pixel_rays_ned(rng.uniform(0, 1, (200, 2)) * [spec.intrinsics.width, spec.intrinsics.height])

    class Elements:
        def directions_ned(self):
            return directions

    prepared = PreparedElements.from_elements(Elements())
    u, v, front = project_w(prepared.w[None], [math.radians(yaw)], [math.radians(pitch)],
                            [math.radians(roll)], spec.intrinsics, spec.distortion)
    expected = camera.project_directions(prepared_directions_ned(prepared))
    assert front.all()
    np.testing.assert_allclose(np.column_stack([u[0], v[0]]), expected, atol=ATOL_PX * 1e3, rtol=0)


def prepared_directions_ned(prepared):
    w = prepared.w
    return np.column_stack([w[:, 2], w[:, 0], w[:, 1]])


def test_estimator_reused_over_images(tromso, spec):
    """One estimator (elements prepared once) gives the same as the one-shot function."""
    _, elements, dense = tromso
    camera, columns, rows = true_skyline(spec, dense, 10.0, 0.2, 0.3)
    estimator = AttitudeEstimator(elements, camera)
    first = estimator.estimate((columns, rows))
    again = estimate_attitude((columns, rows), elements, camera)
    assert first.yaw_deg == pytest.approx(again.yaw_deg, abs=1e-9)


def test_weights_follow_the_dsm_error_with_distance(tromso, spec):
    # The estimator's elements carry the error a coarse DSM gives: a height error of the
    # order of a 20 m cell (seeded, 10 m) seen from each element's distance, 3 draws of it
    # over 36 headings. Weighing the points by that model (EstimateConfig.dsm_sigma_cells,
    # distance alone) beats weighing them alike.
    from dataclasses import replace

    _, elements, dense = tromso
    rng = np.random.default_rng(7)
    land = ~elements.is_sea_horizon
    errors: dict = {"weighted": [], "equal": []}
    for _ in range(3):
        height_error_m = rng.normal(0.0, 10.0, len(elements))
        perturbed = replace(elements, elevation_rad=elements.elevation_rad
                            + np.where(land, height_error_m / elements.ground_distance_m, 0.0))
        for yaw in range(0, 360, 10):
            attitude = (float(yaw), 0.8, -0.6)
            camera, columns, rows = true_skyline(spec, dense, *attitude)
            for name, config in (("weighted", EstimateConfig(dsm_roughness_factor=0.0)),
                                 ("equal", EstimateConfig(dsm_sigma_cells=0.0, dsm_roughness_factor=0.0))):
                guess = AttitudeGuess(-0.6, 0.8, float(yaw))
                estimate = AttitudeEstimator(perturbed, camera, config).estimate((columns, rows), guess)
                errors[name].append(errors_deg(estimate, *attitude)[:2])
    rms = {name: np.sqrt(np.mean(np.square(e), axis=0)) for name, e in errors.items()}
    assert rms["weighted"][0] < 0.9 * rms["equal"][0]          # roll
    assert rms["weighted"][1] < rms["equal"][1]                # pitch


def _scatter_px(camera, elements, height_sigma_m, draws=4000, seed=3):
    """Per element (input order), the standard deviation of its projected row when its
    height is off by N(0, height_sigma_m) (the error the weights model), by Monte Carlo
    through the Camera: the independent truth of the weights' pixel term."""
    rng = np.random.default_rng(seed)
    from dataclasses import replace

    rows = []
    for _ in range(draws // 100):
        error_m = rng.normal(0.0, 1.0, (100, len(elements))) * height_sigma_m
        for e in error_m:
            moved = replace(elements, elevation_rad=elements.elevation_rad
                            + np.arctan(e / elements.ground_distance_m))
            rows.append(camera.project_directions(moved.directions_ned())[:, 1])
    return np.std(np.array(rows), axis=0)


def test_element_scale_is_the_projected_height_error(spec):
    """Each land element's scale is detect_sigma / sqrt(detect_sigma^2 + s^2), s the pixel
    scatter that its height error (a quarter of the 20 m cell, and its roughness) makes
    through the camera, measured here by Monte Carlo; the sea horizon's is 1; near
    elements weigh less."""
    from seacam.terrain.skyline_elements import SkylineElements

    n = 7
    distance = np.array([2e3, 5e3, 1e4, 2e4, 4e4, 1e4, 3.9e4])
    roughness = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 40.0, 0.0])
    sea = np.array([False] * 6 + [True])
    azimuth = np.radians(np.array([-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0])) % (2 * math.pi)
    elements = SkylineElements(azimuth, np.full(n, 0.002), distance, np.full(n, 300.0), sea,
                               np.zeros(n), np.zeros(n), LAT, LON, ALT, 0.13, 6.36e6, None, 20.0, roughness)
    camera = Camera.from_pose(spec, LAT, LON, ALT, camera_attitude(0.0, 0.0, 0.0))
    estimator = AttitudeEstimator(elements, camera)
    by_input = np.empty(n)
    by_input[estimator.prepared.order] = estimator.element_scale
    config = EstimateConfig()
    height_sigma_m = np.hypot(config.dsm_sigma_cells * 20.0, config.dsm_roughness_factor * roughness)
    scatter = _scatter_px(camera, elements, np.where(sea, 0.0, height_sigma_m))
    truth = config.detect_sigma_px / np.hypot(config.detect_sigma_px, scatter)
    np.testing.assert_allclose(by_input[:6], truth[:6], rtol=0.03)   # Monte Carlo: ~1.6 % per sigma
    assert by_input[6] == 1.0
    assert np.all(np.diff(by_input[:5]) > 0)
    assert by_input[5] < by_input[2]  # rougher at the same distance: less weight


def test_rough_terrain_weighs_less(tromso, spec):
    # Height errors that grow with the DSM's own relief around each element (the model of
    # EstimateConfig.dsm_roughness_factor): weighing by it beats weighing by distance alone.
    from dataclasses import replace

    _, elements, dense = tromso
    rng = np.random.default_rng(11)
    land = ~elements.is_sea_horizon
    errors: dict = {"roughness": [], "distance only": []}
    configs = {"roughness": EstimateConfig(), "distance only": EstimateConfig(dsm_roughness_factor=0.0)}
    for _ in range(3):
        height_error_m = rng.normal(0.0, 0.2, len(elements)) * elements.dsm_roughness_m
        perturbed = replace(elements, elevation_rad=elements.elevation_rad
                            + np.where(land, height_error_m / elements.ground_distance_m, 0.0))
        for yaw in range(0, 360, 10):
            attitude = (float(yaw), 0.8, -0.6)
            camera, columns, rows = true_skyline(spec, dense, *attitude)
            for name, config in configs.items():
                estimate = AttitudeEstimator(perturbed, camera, config).estimate(
                    (columns, rows), AttitudeGuess(-0.6, 0.8, float(yaw)))
                errors[name].append(errors_deg(estimate, *attitude)[:2])
    rms = {name: np.sqrt(np.mean(np.square(e), axis=0)) for name, e in errors.items()}
    assert rms["roughness"][0] < 0.9 * rms["distance only"][0]
    assert rms["roughness"][1] < rms["distance only"][1]


def test_element_scale_follows_the_elements_whatever_their_order(spec):
    # Elements given in shuffled azimuth order with their own roughness: each one's scale
    # must be that of its own distance and roughness after the estimator sorts them. The
    # truth: the same elements given already sorted (the order is the only difference).
    from seacam.terrain.skyline_elements import SkylineElements

    rng = np.random.default_rng(5)
    n = 50
    azimuth = rng.permutation(np.linspace(0.0, 2 * math.pi, n, endpoint=False))
    distance = rng.uniform(2e3, 3e4, n)
    roughness = rng.uniform(0.0, 30.0, n)

    def make(order):
        return SkylineElements(azimuth[order], np.full(n, 0.01), distance[order], np.full(n, 300.0),
                               np.zeros(n, bool), np.zeros(n), np.zeros(n), LAT, LON, ALT, 0.13, 6.36e6,
                               None, 20.0, roughness[order])

    camera = Camera.from_pose(spec, LAT, LON, ALT, camera_attitude(0.0, 0.0, 0.0))
    shuffled = AttitudeEstimator(make(np.arange(n)), camera)
    ordered = AttitudeEstimator(make(np.argsort(azimuth)), camera)
    np.testing.assert_allclose(shuffled.prepared.azimuth_rad, ordered.prepared.azimuth_rad)
    np.testing.assert_array_equal(shuffled.element_scale, ordered.element_scale)
    # and the scale is not one value for all (the test would be empty)
    assert np.ptp(ordered.element_scale) > 0.1


def test_outlier_runs_despiking_cannot_remove(tromso, spec, rng):
    """Six runs of 60 columns each (8 % of the width) 80 px off, e.g. a boat's
    superstructure or a detector that followed a cloud: too wide for the 9-column
    despiking, so only the refinement's Cauchy loss keeps the fit on the skyline (a plain
    least squares is pulled ~6 px, 0.03 deg)."""
    _, elements, dense = tromso
    attitude = (222.0, 0.8, -0.7)
    camera, columns, rows = true_skyline(spec, dense, *attitude)
    noisy = rows + rng.normal(0.0, 0.5, rows.size)
    for start in rng.choice(np.arange(0, rows.size - 60, 200), 6, replace=False):
        noisy[start:start + 60] += 80.0
    estimate = estimate_attitude((columns, noisy), elements, camera)
    assert max(errors_deg(estimate, *attitude)) < NOISY_ATOL_DEG
    # the mean residual is the outliers' (~6 px), the median point fits: not rejected
    assert estimate.residual_px > EstimateConfig().max_residual_px
    assert estimate.verdict != "rejected" and estimate.median_residual_px < 1.0


def test_roll_and_pitch_updates_are_bounded_to_5_deg(tromso, spec):
    """One update (eqs. 3.10-3.11) against a detected skyline 600 px lower (atan(600 /
    13043) = 2.6 deg; 3000 px: 13 deg) or turned by 20 deg moves pitch / roll by at most
    5 deg: a skyline matched to the wrong terrain must not spin the camera."""
    from seacam.attitude.estimator.yaw_search import Candidates, SkylineTable, evaluate

    _, elements, dense = tromso
    attitude = (200.0, 1.0, 0.5)
    camera, columns, rows = true_skyline(spec, dense, *attitude)
    estimator = AttitudeEstimator(elements, camera)
    start = Candidates(np.radians([attitude[0]]), np.radians([attitude[1]]), np.radians([attitude[2]]))
    intr = spec.intrinsics

    def one_update(detected_rows):
        table = SkylineTable(columns, detected_rows, np.ones(columns.size), intr.width, 4.0)
        moved = evaluate(estimator.prepared, start, estimator.half_window_rad(start.pitch[0], start.roll[0], 0.0),
                         table, intr, spec.distortion, 1e9, 10, 1)
        return math.degrees(moved.pitch[0] - start.pitch[0]), math.degrees(moved.roll[0] - start.roll[0])

    small, _ = one_update(rows + 600.0)
    assert abs(small) == pytest.approx(math.degrees(math.atan(600.0 / intr.fy)), abs=0.05)
    large, _ = one_update(rows + 3000.0)
    assert abs(large) == pytest.approx(5.0, abs=1e-9)
    turned = rows + (columns - intr.cx) * math.tan(math.radians(20.0))
    _, roll_step = one_update(turned)
    assert abs(roll_step) == pytest.approx(5.0, abs=1e-9)
