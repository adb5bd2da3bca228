"""Where a detected object is and how big it looks (thesis 6.2.3, 4.2): its observed area
on the sea (the footprint of its centre pixel times its pixel count), its position (lat,
lon), its distance from the camera and the camera-to-object angle."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from seacam.geometry import Camera

__all__ = ["ObjectGeometry", "object_geometry"]


@dataclass(frozen=True)
class ObjectGeometry:
    """``area_m2`` observed area (6.2.3); ``lat_deg``, ``lon_deg`` of the blob's centre on
    the sea; ``distance_m`` camera -> object (straight line); ``ground_distance_m`` from
    the camera's foot; ``angle_deg`` from straight down to the object (eq. 4.2);
    ``pixel_m`` the ground size of the centre pixel (square root of its footprint)."""

    area_m2: float
    lat_deg: float
    lon_deg: float
    distance_m: float
    ground_distance_m: float
    angle_deg: float
    pixel_m: float


def object_geometry(camera: Camera, pixels_px: np.ndarray) -> ObjectGeometry | None:
    """The geometry of the object made of ``pixels_px`` (N, 2) (u, v); None where its
    centre's ray misses the sea (above the horizon)."""
    pixels_px = np.asarray(pixels_px, float)
    centre = np.round(pixels_px.mean(axis=0))[None, :]
    footprint = float(camera.pixel_footprint_m2(centre)[0])
    location = camera.locate(pixels_px.mean(axis=0)[None, :])
    if not (np.isfinite(footprint) and np.isfinite(location.lat_deg[0])):
        return None
    return ObjectGeometry(
        area_m2=footprint * len(pixels_px),  # = camera.observed_area_m2(pixels, "center")
        lat_deg=float(location.lat_deg[0]),
        lon_deg=float(location.lon_deg[0]),
        distance_m=float(location.slant_distance_m[0]),
        ground_distance_m=float(location.ground_distance_m[0]),
        angle_deg=float(location.camera_to_object_angle_deg[0]),
        pixel_m=float(np.sqrt(footprint)),
    )
