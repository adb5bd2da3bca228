"""Skyline elements and the attitude estimate against a terrain whose skyline has a closed
form (issue 9): the truth does not come from the ray march the estimator's elements use.

The terrain: a ring ridge round the camera at geodesic distance D = 6 km, its crest
H(theta) = 420 + 150 sin(3 theta) + 40 sin(29 theta + 1) m varying with the true azimuth
theta, a Gaussian cross-section of 600 m width (bilinear drawing between 10 m nodes then
lowers it by at most ~0.02 m, 3e-6 rad), sea inside and outside; drawn bilinear on
a 10 m UTM grid (each node's geodesic distance and azimuth from pyproj.Geod). The camera
100 m above the sea at the centre.

The truth per azimuth: on the effective earth of radius R' = R / (1 - k) (R the WGS84
Gaussian mean radius sqrt(M N) at the camera, written out here; k = 0.13), a point of
height h at geodesic distance r lies at central angle psi = r / R', so in the plane of
the great circle the camera is C = (0, R' + a), the point T = (R' + h)(sin psi, cos psi),
and the elevation is asin((T - C) . up / |T - C|), up = (0, 1). The skyline is the
maximum over r of that elevation along the ridge's analytic profile (scipy's bounded
scalar search), about atan((h - a) / r) - r / (2 R') for these distances.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from seacam.attitude.estimator.estimate import estimate_attitude
from seacam.geometry import camera_attitude, load_camera
from seacam.geometry.camera import Camera
from seacam.terrain import SkylineConfig, skyline_elements

LAT, LON, ALT, K = 63.45, 9.55, 100.0, 0.13
D_M, WIDTH_M, CELL_M = 6000.0, 600.0, 10.0
ELEVATION_ATOL_RAD = 1e-5     # measured 5e-6; refraction alone moves these elements by k D / (2 R) = 6e-5
ATTITUDE_ATOL_DEG = 0.001    # measured 0.0001 deg; 0.23 px of the 45 mm lens


def crest_m(theta):
    return 420.0 + 150.0 * np.sin(3.0 * theta) + 40.0 * np.sin(29.0 * theta + 1.0)


def ridge_m(r, theta):
    return crest_m(theta) * np.exp(-0.5 * ((r - D_M) / WIDTH_M) ** 2)


def gaussian_radius_m(lat_deg):
    a, f = 6378137.0, 1.0 / 298.257223563
    e2 = f * (2.0 - f)
    s2 = math.sin(math.radians(lat_deg)) ** 2
    meridian = a * (1.0 - e2) / (1.0 - e2 * s2) ** 1.5
    normal = a / math.sqrt(1.0 - e2 * s2)
    return math.sqrt(meridian * normal)


def elevation_rad(h, r, r_eff):
    psi = r / r_eff
    t = np.array([(r_eff + h) * math.sin(psi), (r_eff + h) * math.cos(psi)])
    los = t - np.array([0.0, r_eff + ALT])
    return math.asin(los[1] / math.hypot(*los))


def true_skyline_rad(theta, r_eff):
    """The closed-form skyline elevation in true azimuth ``theta`` (module docstring)."""
    best = minimize_scalar(lambda r: -elevation_rad(ridge_m(r, theta), r, r_eff),
                           bounds=(D_M - 3 * WIDTH_M, D_M + 3 * WIDTH_M), method="bounded",
                           options={"xatol": 1e-3})
    return -best.fun


@pytest.fixture(scope="module")
def ring(ring_dsm):
    dsm = ring_dsm(LAT, LON, ridge_m, D_M + 5 * WIDTH_M, CELL_M, 0.01)
    elements = skyline_elements(dsm, LAT, LON, ALT, SkylineConfig(n_lines=720, refraction=K))
    return dsm, elements


def test_skyline_elements_match_the_closed_form(ring):
    _, elements = ring
    r_eff = gaussian_radius_m(LAT) / (1.0 - K)
    assert elements.radius_m == pytest.approx(gaussian_radius_m(LAT), rel=1e-9)
    assert not elements.is_sea_horizon.any()
    azimuth = elements.azimuth_rad[::8]
    truth = np.array([true_skyline_rad(a, r_eff) for a in azimuth])
    np.testing.assert_allclose(elements.elevation_rad[::8], truth, atol=ELEVATION_ATOL_RAD, rtol=0)
    np.testing.assert_allclose(elements.ground_distance_m[::8], D_M, atol=60.0)
    # without refraction the elements would be k D / (2 R) lower: more than the tolerance
    geometric = np.array([true_skyline_rad(a, gaussian_radius_m(LAT)) for a in azimuth])
    assert np.min(truth - geometric) > 5 * ELEVATION_ATOL_RAD


@pytest.mark.parametrize("attitude", [(30.0, 1.5, 0.4), (200.0, 2.5, -1.0)])
def test_estimate_against_the_closed_form_skyline(ring, attitude):
    """The detected skyline is the closed form projected by the true camera."""
    _, elements = ring
    r_eff = gaussian_radius_m(LAT) / (1.0 - K)
    spec = load_camera("lumix-gf6-45mm")
    camera = Camera.from_pose(spec, LAT, LON, ALT, camera_attitude(*attitude), K)
    theta = np.radians(attitude[0]) + np.radians(np.linspace(-12.0, 12.0, 1200))
    el = np.array([true_skyline_rad(a, r_eff) for a in theta])
    ned = np.column_stack([np.cos(el) * np.cos(theta), np.cos(el) * np.sin(theta), -np.sin(el)])
    pixels = camera.project_directions(ned)
    inside = np.isfinite(pixels).all(axis=1)
    pixels = pixels[inside]
    columns = np.arange(spec.intrinsics.width, dtype=float)
    rows = np.interp(columns, pixels[:, 0], pixels[:, 1])
    assert np.all((rows > 0) & (rows < spec.intrinsics.height))
    estimate = estimate_attitude((columns, rows), elements, camera)
    assert estimate.yaw_observable and estimate.verdict == "ok"
    yaw_error = (estimate.yaw_deg - attitude[0] + 180.0) % 360.0 - 180.0
    errors = (estimate.roll_deg - attitude[2], estimate.pitch_deg - attitude[1], yaw_error)
    assert max(abs(e) for e in errors) < ATTITUDE_ATOL_DEG, errors
