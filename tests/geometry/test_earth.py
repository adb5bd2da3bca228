import math

import numpy as np
import pytest
from pyproj import Geod

from seacam.geometry import (
    LocalFrame,
    curvature_drop_m,
    horizon_dip_rad,
    horizon_distance_m,
    horizon_points_ned,
    local_radius_m,
    relative_elevation_m,
    sphere_coordinates,
    sphere_point_ned,
    utm_crs_for,
)
from seacam.geometry.earth import refract_ned, unrefract_ned

R63 = local_radius_m(63.0)


def test_local_radius_between_meridian_and_prime_vertical():
    m, n = local_radius_m(63, 0.0), local_radius_m(63, 90.0)
    assert m < local_radius_m(63) < n
    assert local_radius_m(63) == pytest.approx(math.sqrt(m * n))
    assert local_radius_m(0, 90.0) == pytest.approx(6378137.0)


def test_horizon_dip_at_120_m_is_about_0_35_deg():
    # thesis eq. 4.3 (geometric, no refraction): arccos(R / (R + a))
    dip = horizon_dip_rad(120.0, R63, refraction=0.0)
    assert math.degrees(dip) == pytest.approx(0.35, abs=0.005)
    assert dip == pytest.approx(math.acos(R63 / (R63 + 120.0)), rel=1e-6)


def test_refraction_shrinks_the_dip_by_sqrt_of_1_minus_k():
    geometric = horizon_dip_rad(120.0, R63, 0.0)
    assert horizon_dip_rad(120.0, R63, 0.13) == pytest.approx(geometric * math.sqrt(0.87), rel=1e-4)


def test_horizon_points_are_tangent_lines_of_sight():
    points = horizon_points_ned(120.0, R63, 16, refraction=0.0)
    camera = np.array([0, 0, -120.0])
    centre = np.array([0, 0, R63])
    to_point = points - camera
    radius = points - centre
    # tangent: line of sight perpendicular to the earth's radius at the horizon
    cosines = np.einsum("ij,ij->i", to_point, radius) / (
        np.linalg.norm(to_point, axis=1) * np.linalg.norm(radius, axis=1)
    )
    assert np.abs(cosines).max() < 1e-9
    depression = np.arctan2(to_point[:, 2], np.hypot(to_point[:, 0], to_point[:, 1]))
    assert np.allclose(depression, horizon_dip_rad(120.0, R63, 0.0), atol=1e-12)


def test_eq_3_1_relative_elevation_closed_forms():
    # an element at the camera's own height at zero distance sits exactly on the line of sight
    assert relative_elevation_m(50.0, 50.0, 0.0, R63, 0.0) == pytest.approx(0.0)
    # the drop of a sea-level point 20 km away is about d^2 / 2R (~31 m)
    d = 20_000.0
    assert curvature_drop_m(d, R63, 0.0) == pytest.approx(d * d / (2 * R63), rel=1e-3)
    assert curvature_drop_m(d, R63, 0.13) == pytest.approx(0.87 * d * d / (2 * R63), rel=1e-3)


def test_refraction_lifts_a_20_km_ridge_by_about_0_01_deg():
    d = 20_000.0
    point = sphere_point_ned(d, 0.3, 500.0, R63)
    camera = np.array([0, 0, -100.0])

    def elevation(p):
        v = p - camera
        return math.degrees(math.atan2(-v[2], math.hypot(v[0], v[1])))

    lift = elevation(refract_ned(point, R63, 0.13) - 0 + 0) - elevation(point)
    assert lift == pytest.approx(math.degrees(0.13 * d / (2 * R63)), rel=0.02)
    assert 0.008 < lift < 0.015
    assert np.allclose(unrefract_ned(refract_ned(point, R63, 0.13), R63, 0.13), point, atol=1e-6)


def test_sphere_point_round_trip():
    points = sphere_point_ned(np.array([10.0, 5e3, 4e4]), np.array([0.1, 2.0, 5.5]), np.array([0.0, 30, 800]), R63)
    d, a, h = sphere_coordinates(points, R63)
    assert np.allclose(d, [10.0, 5e3, 4e4], atol=1e-6) and np.allclose(a, [0.1, 2.0, 5.5]) and np.allclose(h, [0, 30, 800], atol=1e-6)


def test_horizon_distance_of_a_120_m_camera():
    assert horizon_distance_m(120.0, R63, 0.0) == pytest.approx(math.sqrt(2 * R63 * 120.0), rel=1e-4)


def test_local_frame_round_trip_and_agrees_with_geodesic_distance():
    frame = LocalFrame(69.65, 18.95, 0.0)
    lat, lon = 69.70, 19.05
    ned = frame.geodetic_to_ned(lat, lon, 0.0)
    back = frame.ned_to_geodetic(ned)
    assert back[0] == pytest.approx(lat, abs=1e-10) and back[1] == pytest.approx(lon, abs=1e-10)
    az, _, dist = Geod(ellps="WGS84").inv(18.95, 69.65, lon, lat)
    assert math.degrees(math.atan2(ned[1], ned[0])) == pytest.approx(az, abs=1e-3)
    assert math.hypot(ned[0], ned[1]) == pytest.approx(dist, rel=1e-6)
    assert ned[2] == pytest.approx(dist**2 / (2 * local_radius_m(69.65, az)), rel=1e-2)


def test_destination_matches_the_frame():
    frame = LocalFrame(63.0, 9.0)
    lat, lon = frame.destination(math.radians(30.0), 1000.0)
    ned = frame.geodetic_to_ned(lat, lon, 0.0)
    assert math.hypot(ned[0], ned[1]) == pytest.approx(1000.0, rel=1e-6)


def test_utm_zone():
    assert utm_crs_for(69.6, 18.9).to_epsg() == 32634
    assert utm_crs_for(63.5, 9.5).to_epsg() == 32632
