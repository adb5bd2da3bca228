"""The earth's curvature as a camera sees it: local radius, horizon dip, horizon points,
the drop of a distant point (thesis eqs. 3.1, 4.3, 4.4), and atmospheric refraction.

Refraction is modelled the standard geodetic way: a line of sight grazing the surface
bends with a curvature ``k / R``, which is the same as straight lines over an earth of
effective radius ``R / (1 - k)`` (k = 0.13 is the usual coefficient; 0 is the geometric
earth the thesis uses). Arc distances along the surface and heights are the same in both
models, so a point maps between them by (ground distance, azimuth, height).

Local frame: north-east-down (NED) metres with its origin at sea level below the camera,
the sea a sphere of the local radius centred at (0, 0, R).
"""

from __future__ import annotations

import math

import numpy as np

from seacam.geometry.projection import rescale_kernel
from seacam.validate import finite, in_range, positive

__all__ = [
    "WGS84_A_M",
    "WGS84_F",
    "DEFAULT_REFRACTION",
    "local_radius_m",
    "effective_radius_m",
    "horizon_dip_rad",
    "horizon_distance_m",
    "horizon_points_ned",
    "sphere_point_ned",
    "sphere_coordinates",
    "relative_elevation_m",
    "curvature_drop_m",
    "refract_ned",
    "unrefract_ned",
]

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
_E2 = WGS84_F * (2.0 - WGS84_F)
DEFAULT_REFRACTION = 0.13


def _check_refraction(refraction: float) -> float:
    return in_range("refraction", refraction, -1.0, 0.99)


def local_radius_m(lat_deg: float, azimuth_deg: float | None = None) -> float:
    """WGS84 radius of curvature at a latitude.

    Without ``azimuth_deg``: the Gaussian mean radius sqrt(M N), the sphere that best fits
    the ellipsoid around the point. With it: Euler's radius of the normal section in that
    direction, 1 / (cos^2 a / M + sin^2 a / N).
    """
    lat = math.radians(in_range("lat_deg", lat_deg, -90.0, 90.0))
    w = math.sqrt(1.0 - _E2 * math.sin(lat) ** 2)
    meridian = WGS84_A_M * (1.0 - _E2) / w**3
    prime_vertical = WGS84_A_M / w
    if azimuth_deg is None:
        return math.sqrt(meridian * prime_vertical)
    a = math.radians(finite("azimuth_deg", azimuth_deg))
    return 1.0 / (math.cos(a) ** 2 / meridian + math.sin(a) ** 2 / prime_vertical)


def effective_radius_m(radius_m: float, refraction: float = DEFAULT_REFRACTION) -> float:
    """Radius of the earth on which lines of sight are straight: R / (1 - k)."""
    return positive("radius_m", radius_m) / (1.0 - _check_refraction(refraction))


def horizon_dip_rad(
    altitude_m: float, radius_m: float, refraction: float = DEFAULT_REFRACTION
) -> float:
    """Angle of the sea horizon below the horizontal, eq. 4.3: arccos(R / (R + a))."""
    altitude = positive("altitude_m", altitude_m)
    r = effective_radius_m(radius_m, refraction)
    # arccos loses precision near 1; this is the same angle.
    return math.atan(math.sqrt(altitude * (2.0 * r + altitude)) / r)


def horizon_distance_m(
    altitude_m: float, radius_m: float, refraction: float = DEFAULT_REFRACTION
) -> float:
    """Ground (arc) distance from the camera's foot to the sea horizon, metres."""
    return effective_radius_m(radius_m, refraction) * horizon_dip_rad(
        altitude_m, radius_m, refraction
    )


def sphere_point_ned(
    ground_distance_m: np.ndarray,
    azimuth_rad: np.ndarray,
    height_m: np.ndarray,
    radius_m: float,
) -> np.ndarray:
    """NED (..., 3) of points ``height_m`` above a sphere, ``ground_distance_m`` along its
    surface from the origin in direction ``azimuth_rad`` (clockwise from north).

    With ``height_m = 0`` and the horizon's distance this is eq. 4.4 rotated in azimuth.
    """
    d = np.asarray(ground_distance_m, dtype=np.float64)
    a = np.asarray(azimuth_rad, dtype=np.float64)
    h = np.asarray(height_m, dtype=np.float64)
    gamma = d / radius_m
    horizontal = (radius_m + h) * np.sin(gamma)
    down = radius_m - (radius_m + h) * np.cos(gamma)
    return np.stack(np.broadcast_arrays(horizontal * np.cos(a), horizontal * np.sin(a), down), -1)


def sphere_coordinates(points_ned: np.ndarray, radius_m: float):
    """Inverse of :func:`sphere_point_ned`: (ground_distance_m, azimuth_rad, height_m)."""
    p = np.asarray(points_ned, dtype=np.float64)
    horizontal = np.hypot(p[..., 0], p[..., 1])
    vertical = radius_m - p[..., 2]
    gamma = np.arctan2(horizontal, vertical)
    height = np.hypot(horizontal, vertical) - radius_m
    azimuth = np.mod(np.arctan2(p[..., 1], p[..., 0]), 2.0 * math.pi)
    return radius_m * gamma, azimuth, height


def horizon_points_ned(
    altitude_m: float,
    radius_m: float,
    n_points: int = 360,
    refraction: float = DEFAULT_REFRACTION,
) -> np.ndarray:
    """``n_points`` apparent sea-horizon points around the camera, NED (n, 3), eq. 4.4.

    The points lie on the effective sphere, so the straight line from the camera to each
    is the apparent (refracted) line of sight to the horizon.
    """
    r = effective_radius_m(radius_m, refraction)
    gamma = horizon_dip_rad(altitude_m, radius_m, refraction)
    azimuth = np.linspace(0.0, 2.0 * math.pi, int(n_points), endpoint=False)
    return sphere_point_ned(np.full_like(azimuth, r * gamma), azimuth, 0.0, r)


def relative_elevation_m(
    element_height_m: np.ndarray,
    camera_height_m: float,
    ground_distance_m: np.ndarray,
    radius_m: float,
    refraction: float = DEFAULT_REFRACTION,
) -> np.ndarray:
    """Height of a terrain element above the camera's horizontal line of sight, eq. 3.1:
    e_element - (r + e_camera) / cos(gamma) + r, with gamma = distance / r on the
    effective earth."""
    r = effective_radius_m(radius_m, refraction)
    gamma = np.asarray(ground_distance_m, dtype=np.float64) / r
    return np.asarray(element_height_m, dtype=np.float64) - (r + camera_height_m) / np.cos(gamma) + r


def curvature_drop_m(
    ground_distance_m: np.ndarray, radius_m: float, refraction: float = DEFAULT_REFRACTION
) -> np.ndarray:
    """How far a sea-level point at ``ground_distance_m`` lies below the camera's
    horizontal plane through its foot (metres, positive down), eq. 3.1 with zero heights."""
    return -relative_elevation_m(0.0, 0.0, ground_distance_m, radius_m, refraction)


def _rescale(points_ned: np.ndarray, r_from: float, r_to: float) -> np.ndarray:
    """Points over the sphere of ``r_from`` -> the same (arc distance, azimuth, height)
    over the sphere of ``r_to``, shape kept; the compiled kernel of
    :mod:`seacam.geometry.projection`, which projection uses too."""
    points = np.asarray(points_ned, dtype=np.float64)
    flat = np.ascontiguousarray(points.reshape(-1, 3))
    out = np.empty_like(flat)
    rescale_kernel(flat, r_from, r_to, out)
    return out.reshape(points.shape)


def refract_ned(points_ned: np.ndarray, radius_m: float, refraction: float) -> np.ndarray:
    """True NED points (..., 3) -> where they appear along straight lines of sight
    (effective earth)."""
    if refraction == 0.0:
        return np.asarray(points_ned, dtype=np.float64)
    return _rescale(points_ned, radius_m, effective_radius_m(radius_m, refraction))


def unrefract_ned(points_ned: np.ndarray, radius_m: float, refraction: float) -> np.ndarray:
    """Inverse of :func:`refract_ned`."""
    if refraction == 0.0:
        return np.asarray(points_ned, dtype=np.float64)
    return _rescale(points_ned, effective_radius_m(radius_m, refraction), radius_m)
