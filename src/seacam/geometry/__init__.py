"""Camera and earth geometry: where a pixel is on the sea, what a camera sees, how big a
pixel is on the ground, where the horizon is (thesis 3.2.3, 4.2.2-4.2.4, 5.2.5-5.2.6,
6.2.3). Conventions: docs/conventions.md."""

from seacam.geometry.camera import Camera, SeaLocation
from seacam.geometry.cameras import CameraSpec, camera_names, load_camera, parse_camera
from seacam.geometry.earth import (
    DEFAULT_REFRACTION,
    curvature_drop_m,
    effective_radius_m,
    horizon_dip_rad,
    horizon_distance_m,
    horizon_points_ned,
    local_radius_m,
    relative_elevation_m,
    sphere_coordinates,
    sphere_point_ned,
)
from seacam.geometry.geodesy import GEOD, LocalFrame, crs_to_geodetic, geodetic_to_crs, utm_crs_for
from seacam.geometry.intrinsics import Distortion, Intrinsics
from seacam.geometry.orientation import (
    Mount,
    body_attitude,
    body_attitude_deg,
    camera_attitude,
    camera_attitude_deg,
)

__all__ = [
    "Camera", "SeaLocation",
    "CameraSpec", "camera_names", "load_camera", "parse_camera",
    "DEFAULT_REFRACTION", "curvature_drop_m", "effective_radius_m", "horizon_dip_rad",
    "horizon_distance_m", "horizon_points_ned", "local_radius_m", "relative_elevation_m",
    "sphere_coordinates", "sphere_point_ned",
    "GEOD", "LocalFrame", "crs_to_geodetic", "geodetic_to_crs", "utm_crs_for",
    "Distortion", "Intrinsics",
    "Mount", "body_attitude", "body_attitude_deg", "camera_attitude", "camera_attitude_deg",
]
