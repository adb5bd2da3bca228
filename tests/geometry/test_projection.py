"""The camera and lens kernel (geometry/projection.py) against OpenCV, scipy and closed forms."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seacam.geometry import Camera, Distortion, Intrinsics, camera_attitude, load_camera
from seacam.geometry.earth import refract_ned, unrefract_ned
from seacam.geometry.orientation import NED_FROM_ZERO_CAMERA, w_from_ned
from seacam.geometry.projection import back_project_kernel, camera_from_w_into, project_kernel

# A skewed sensor: the skew term K[0, 1] (px) is large enough that its sign moves pixels
# by tens of pixels.
SKEWED = Intrinsics(1100.0, 1098.0, 702.0, 468.0, 1404, 936, skew=40.0)
LENS = Distortion(-0.12, 0.03, 0.0007, -0.0004, 0.002)


def k_matrix(k: Intrinsics) -> np.ndarray:
    return np.array([[k.fx, k.skew, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])


def opencv_pixels(directions_camera: np.ndarray, k: Intrinsics, d: Distortion) -> np.ndarray:
    """OpenCV's projection with the full K: cv2.projectPoints with an identity camera
    matrix gives the distorted normalised point, cv2.perspectiveTransform applies K (skew
    included; cv2.projectPoints itself has no skew)."""
    distorted, _ = cv2.projectPoints(directions_camera.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), np.eye(3),
                                     d.coefficients)
    return cv2.perspectiveTransform(distorted.reshape(-1, 1, 2), k_matrix(k)).reshape(-1, 2)


def opencv_normalized(pixels: np.ndarray, k: Intrinsics, d: Distortion) -> np.ndarray:
    """OpenCV's inverse with the full K: K^-1 by cv2.perspectiveTransform, then
    cv2.undistortPoints with an identity camera matrix, iterated to 1e-15."""
    distorted = cv2.perspectiveTransform(pixels.reshape(-1, 1, 2), np.linalg.inv(k_matrix(k)))
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 1000, 1e-15)
    return cv2.undistortPoints(distorted, np.eye(3), d.coefficients, criteria=criteria).reshape(-1, 2)


def test_skew_projects_as_opencvs_camera_matrix():
    rng = np.random.default_rng(3)
    normalized = rng.uniform(-0.5, 0.5, (500, 2))
    directions = np.column_stack([normalized, np.ones(len(normalized))])
    for d in (Distortion(), LENS):
        expected = opencv_pixels(directions, SKEWED, d)
        assert np.allclose(d.distort(normalized, SKEWED), expected, atol=1e-9, rtol=0)
    # the skew really moves the pixels: a sign flip would be off by 2 s y
    assert np.abs(2 * SKEWED.skew * normalized[:, 1]).max() > 30


def test_skew_back_projects_as_opencvs_camera_matrix():
    rng = np.random.default_rng(4)
    pixels = rng.uniform([0, 0], [SKEWED.width - 1, SKEWED.height - 1], (500, 2))
    for d in (Distortion(), LENS):
        expected = opencv_normalized(pixels, SKEWED, d)
        assert np.allclose(d.undistort(pixels, SKEWED), expected, atol=1e-12, rtol=0)


def test_posed_camera_with_skew_matches_opencv_both_ways():
    spec = replace(load_camera("dji-fc350"), intrinsics=replace(load_camera("dji-fc350").intrinsics, skew=25.0),
                   distortion=Distortion(-0.05, 0.01, 0.0005, -0.0003))
    camera = Camera.from_pose(spec, 63.0, 9.0, 150.0, camera_attitude(40.0, -30.0, 5.0))
    rng = np.random.default_rng(5)
    directions_ned = camera.ned_from_camera.apply(
        np.column_stack([rng.uniform(-0.6, 0.6, (300, 2)), np.ones(300)]))
    in_camera = camera.ned_from_camera.inv().apply(directions_ned)
    expected = opencv_pixels(in_camera, spec.intrinsics, spec.distortion)
    assert np.allclose(camera.project_directions(directions_ned), expected, atol=1e-8, rtol=0)
    rays = camera.pixel_rays_ned(expected)
    unit = directions_ned / np.linalg.norm(directions_ned, axis=1, keepdims=True)
    assert np.allclose(rays, unit, atol=1e-12, rtol=0)


@settings(max_examples=100, deadline=None)
@given(st.floats(-720, 720), st.floats(-90, 90), st.floats(-720, 720))
def test_eq_3_7_matrix_is_scipys(yaw_deg, pitch_deg, roll_deg):
    """The yaw search's compiled matrix is camera_attitude's (scipy) in the w frame."""
    m = np.empty((3, 3))
    camera_from_w_into(math.radians(yaw_deg), math.radians(pitch_deg), math.radians(roll_deg), m)
    ned_from_camera = camera_attitude(yaw_deg, pitch_deg, roll_deg).as_matrix()
    w_from_camera = w_from_ned(ned_from_camera.T).T  # rows of NED -> rows of w
    assert np.allclose(m, w_from_camera.T, atol=1e-14)


def test_w_frame_is_the_zero_attitude_camera():
    """The thesis's w (east, down, north) is the camera frame at zero attitude."""
    axes_ned = NED_FROM_ZERO_CAMERA.as_matrix().T  # camera x, y, z axes in NED
    assert np.allclose(w_from_ned(axes_ned), np.eye(3))


@settings(max_examples=150, deadline=None)
@given(st.floats(1.0, 2.0e6), st.floats(0.0, 360.0), st.floats(-500.0, 3000.0), st.floats(-0.5, 0.9))
def test_refraction_series_and_libm_agree_with_earth(distance_m, azimuth_deg, height_m, refraction):
    """The kernel's refraction (series inside 400 km, libm beyond), in projection and in
    earth.refract_ned / unrefract_ned, is the effective-earth map built in closed form:
    the point at the same arc distance, azimuth and height over the sphere of R / (1 - k)
    (earth.sphere_point_ned, numpy and libm)."""
    from seacam.geometry.earth import effective_radius_m, sphere_point_ned

    spec = load_camera("dji-fc350")
    camera = Camera.from_pose(spec, 63.0, 9.0, 500.0, camera_attitude(azimuth_deg, -2.0, 0.0), refraction)
    point = sphere_point_ned(distance_m, math.radians(azimuth_deg), height_m, camera.radius_m)[None]
    r_eff = effective_radius_m(camera.radius_m, refraction)
    apparent = sphere_point_ned(distance_m, math.radians(azimuth_deg), height_m, r_eff)[None]
    origin = sphere_point_ned(0.0, 0.0, 500.0, r_eff)
    expected = camera.project_directions(apparent - origin)
    got = camera.project_ned(point)
    assert np.isfinite(got).all() == np.isfinite(expected).all()
    assert np.allclose(got, expected, atol=1e-6, equal_nan=True)
    tolerance = 1e-6 * max(1.0, distance_m / 1e3)
    assert np.allclose(refract_ned(point, camera.radius_m, refraction), apparent, atol=tolerance, rtol=0)
    assert np.allclose(unrefract_ned(apparent, camera.radius_m, refraction), point, atol=tolerance, rtol=0)


def test_back_projection_beyond_the_series_takes_the_exact_path():
    """A camera 20 km up sees the sea horizon 505 km away: past the series' 400 km the
    kernel's scalar pass (libm) takes over, and the round trip still closes."""
    spec = load_camera("dji-fc350")
    camera = Camera.from_pose(spec, 63.0, 9.0, 20000.0, camera_attitude(0.0, -3.5, 0.0))
    rows = np.arange(0.0, spec.intrinsics.height, 7.0)
    pixels = np.column_stack([np.full_like(rows, 2000.0), rows])
    points = camera.back_project_sea(pixels)
    distance = np.hypot(points[:, 0], points[:, 1])
    assert np.nanmax(distance) > 400e3 and np.nanmin(distance) < 400e3
    finite = np.isfinite(points[:, 0])
    assert np.allclose(camera.project_ned(points[finite]), pixels[finite], atol=1e-5)
    counted = np.empty((finite.sum(), 2))
    slow = project_kernel(np.ascontiguousarray(points[finite]), camera._camera_from_ned,
                          camera._apparent_position(), camera.radius_m, camera.effective_radius_m, True,
                          camera._lens, counted)
    assert 0 < slow < finite.sum()


def test_strong_lens_falls_back_to_newton_and_still_inverts():
    """A lens strong enough that the fixed chord steps do not converge at the corners:
    the scalar Newton pass redoes those pixels, to the same 1e-12 as OpenCV."""
    k = Intrinsics(500.0, 500.0, 639.5, 479.5, 1280, 960)
    d = Distortion(-0.25, 0.06, 0.001, -0.001, 0.0)
    spec = replace(load_camera("dji-fc350"), intrinsics=k, distortion=d)
    camera = Camera.from_pose(spec, 63.0, 9.0, 100.0, camera_attitude(0.0, -89.0, 0.0))
    u, v = np.meshgrid(np.arange(0.0, 1280.0, 20.0), np.arange(0.0, 960.0, 20.0))
    pixels = np.column_stack([u.ravel(), v.ravel()])
    out = np.empty((len(pixels), 3))
    slow = back_project_kernel(pixels, camera._ned_from_camera, camera._apparent_position(),
                               camera.effective_radius_m, camera.radius_m, camera.effective_radius_m, True,
                               camera._lens, out)
    assert slow > 0
    assert np.allclose(camera.project_ned(out), pixels, atol=1e-6)
    assert np.allclose(d.undistort(pixels, k), opencv_normalized(pixels, k, d), atol=1e-11, rtol=0)


def test_nan_and_infinite_inputs_give_nan():
    camera = Camera.from_pose(load_camera("dji-fc350"), 63.0, 9.0, 100.0, camera_attitude(0.0, -45.0, 0.0))
    bad = np.array([[np.nan, 10.0], [np.inf, 10.0], [10.0, -np.inf]])
    assert np.isnan(camera.back_project_sea(bad)).all()
    assert np.isnan(camera.pixel_rays_ned(bad)).all()
    assert np.isnan(camera.project_ned([[np.nan, 0.0, 0.0], [np.inf, 0.0, 0.0]])).all()


@pytest.mark.parametrize("distortion", [Distortion(), LENS])
def test_skewed_camera_back_projects_onto_opencvs_rays(distortion):
    """Sea points of skewed pixels lie on OpenCV's rays, and project back to the pixels."""
    spec = replace(load_camera("dji-fc350"), intrinsics=SKEWED, distortion=distortion)
    camera = Camera.from_pose(spec, 63.0, 9.0, 150.0, camera_attitude(40.0, -50.0, 5.0), refraction=0.0)
    rng = np.random.default_rng(6)
    pixels = rng.uniform([0, 0], [SKEWED.width - 1, SKEWED.height - 1], (400, 2))
    points = camera.back_project_sea(pixels)
    assert np.isfinite(points).all()
    normalized = opencv_normalized(pixels, SKEWED, distortion)
    rays = camera.ned_from_camera.apply(np.column_stack([normalized, np.ones(len(pixels))]))
    along = points - camera.position_ned
    cross = np.linalg.norm(np.cross(along, rays), axis=1) / np.linalg.norm(rays, axis=1)
    assert cross.max() < 1e-7 * np.linalg.norm(along, axis=1).max()
    assert np.allclose(camera.project_ned(points), pixels, atol=1e-7)


def test_search_kernel_projects_skew_as_opencv():
    """The yaw search's kernel (w frame, eq. 3.7 compiled) gives OpenCV's pixels too."""
    from seacam.geometry.projection import lens_array, project_w_kernel

    rng = np.random.default_rng(7)
    yaw, pitch, roll = 0.7, -0.1, 0.05
    in_camera = np.column_stack([rng.uniform(-0.5, 0.5, (200, 2)), np.ones(200)])
    ned = camera_attitude(*np.degrees([yaw, pitch, roll])).apply(in_camera)
    u, v = np.empty((1, 200)), np.empty((1, 200))
    project_w_kernel(w_from_ned(ned)[None], np.array([yaw]), np.array([pitch]), np.array([roll]),
                     lens_array(SKEWED, LENS), 1e-6, u, v)
    expected = opencv_pixels(in_camera, SKEWED, LENS)
    assert np.allclose(np.column_stack([u[0], v[0]]), expected, atol=1e-8, rtol=0)


def back_project_grid(camera, step_px):
    """Every ``step_px``-th pixel of the image back-projected by the kernel: the pixels,
    their sea points and how many pixels the kernel's scalar pass redid."""
    k = camera.intrinsics
    u, v = np.meshgrid(np.arange(0.0, k.width, step_px), np.arange(0.0, k.height, step_px))
    pixels = np.ascontiguousarray(np.column_stack([u.ravel(), v.ravel()]))
    points = np.empty((len(pixels), 3))
    slow = back_project_kernel(pixels, camera._ned_from_camera, camera._apparent_position(),
                               camera.effective_radius_m, camera.radius_m, camera.effective_radius_m,
                               camera.refraction != 0.0, camera._lens, points)
    return pixels, points, slow


def test_wide_lens_settles_every_pixel_in_the_vectorised_pass():
    """A wide angle with all five coefficients (dji-fc350, corners at r = 1.0): the series
    start is 2e-2 off in the corners, so the fixed chord steps leave most pixels
    unsettled; the vectorised Newton polish settles every one of them (none falls to the
    scalar pass), and the sea points lie on OpenCV's rays."""
    spec = replace(load_camera("dji-fc350"), distortion=LENS)
    camera = Camera.from_pose(spec, 63.0, 9.0, 150.0, camera_attitude(40.0, -89.0, 5.0), refraction=0.0)
    k = spec.intrinsics
    pixels, points, slow = back_project_grid(camera, 7.0)
    assert slow == 0
    assert np.isfinite(points).all()
    rays = camera.ned_from_camera.apply(np.column_stack([opencv_normalized(pixels, k, LENS), np.ones(len(pixels))]))
    along = points - camera.position_ned
    cross = np.linalg.norm(np.cross(along, rays), axis=1) / np.linalg.norm(rays, axis=1)
    assert cross.max() < 1e-9 * np.linalg.norm(along, axis=1).max()
    assert np.abs(camera.project_ned(points) - pixels).max() < 1e-9


def test_thesis_lens_settles_in_the_fixed_chord_steps():
    """The benchmark's lens on the table 3.1 camera: the start and its own Jacobian
    settle every pixel in two chord steps (no Newton polish, no scalar pass) to 1e-11 px."""
    spec = replace(load_camera("lumix-gf6-45mm"), distortion=Distortion(-0.05, 0.01, 0.0005, -0.0005, 0.0))
    camera = Camera.from_pose(spec, 69.6, 18.9, 120.0, camera_attitude(30.0, -35.0, 1.0))
    k = spec.intrinsics
    pixels, points, slow = back_project_grid(camera, 11.0)
    assert slow == 0
    finite = np.isfinite(points[:, 0])
    assert finite.mean() > 0.9
    assert np.abs(camera.project_ned(points[finite]) - pixels[finite]).max() < 1e-10
    assert np.allclose(spec.distortion.undistort(pixels, k), opencv_normalized(pixels, k, spec.distortion),
                       atol=1e-13, rtol=0)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 0.95), st.floats(0.0, 360.0), st.floats(-500.0, 12000.0), st.floats(-0.5, 0.9))
def test_refraction_series_height_is_exact(arc_fraction, azimuth_deg, height_m, refraction):
    """The kernels' refraction of a point at any height (the height from its binomial
    series, no square root) within the series' arcs (1/16 rad on both spheres) is the
    closed-form effective-earth point to 1e-8 m, both ways."""
    from seacam.geometry.earth import effective_radius_m, local_radius_m, sphere_point_ned
    from seacam.geometry.projection import rescale_kernel

    radius = local_radius_m(63.0)
    r_eff = effective_radius_m(radius, refraction)
    distance_m = arc_fraction * min(radius, r_eff) / 16.0
    true = sphere_point_ned(distance_m, math.radians(azimuth_deg), height_m, radius)[None]
    apparent = sphere_point_ned(distance_m, math.radians(azimuth_deg), height_m, r_eff)[None]
    out = np.empty((1, 3))
    assert rescale_kernel(np.ascontiguousarray(true), radius, r_eff, out) == 0  # the series, not libm
    assert np.allclose(out, apparent, atol=1e-8, rtol=0)
    assert rescale_kernel(np.ascontiguousarray(apparent), r_eff, radius, out) == 0
    assert np.allclose(out, true, atol=1e-8, rtol=0)
