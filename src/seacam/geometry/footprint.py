"""What a camera sees from an altitude: ground resolution at the image centre, the
footprint on the sea and the thesis targets' apparent sizes there (5.2.5-5.2.6)."""

from __future__ import annotations

import numpy as np
from shapely.geometry import Point, Polygon

from seacam.geometry.camera import Camera
from seacam.geometry.cameras import CameraSpec
from seacam.geometry.objects import STANDARD_OBJECTS, apparent_size_px
from seacam.geometry.orientation import camera_attitude
from seacam.validate import in_range, positive

__all__ = ["footprint_report"]


def footprint_report(spec: CameraSpec, altitude_m: float, pitch_deg: float, roll_deg: float, lat_deg: float) -> dict:
    """Ground resolution, footprint and target sizes of a camera at an altitude and pitch."""
    positive("altitude_m", altitude_m)
    in_range("pitch_deg", pitch_deg, -90, 90)
    camera = Camera.from_pose(spec, lat_deg, 0.0, altitude_m, camera_attitude(0.0, pitch_deg, roll_deg))
    k = spec.intrinsics
    centre_px = np.array([[k.cx, k.cy]])
    location = camera.locate(centre_px)
    centre_ned = location.points_ned[0]
    sees_sea = bool(np.isfinite(centre_ned).all())
    polygon = camera.footprint_ned()
    outline = Polygon(polygon[:, [1, 0]])  # (east, north)
    distances = np.hypot(polygon[:, 0], polygon[:, 1])
    w, h = k.width - 0.5, k.height - 0.5
    edges = camera.back_project_sea(np.array([[-0.5, h], [w, h], [-0.5, -0.5], [w, -0.5]]))
    report = {
        "camera": spec.name, "altitude_m": altitude_m, "pitch_deg": pitch_deg, "roll_deg": roll_deg,
        "image_centre_on_sea": sees_sea,
        "horizon_in_image": bool(len(camera.horizon_pixels(720)) > 0),
        "footprint_area_km2": outline.area / 1e6,
        "footprint_nearest_m": 0.0 if outline.contains(Point(0.0, 0.0)) else float(outline.exterior.distance(Point(0.0, 0.0))),
        "footprint_farthest_m": float(distances.max()),
        "bottom_edge_width_m": float(np.linalg.norm(edges[1] - edges[0])),
        "top_edge_width_m": float(np.linalg.norm(edges[3] - edges[2])),
    }
    if sees_sea:
        across, along = camera.pixel_size_m(centre_px)
        report.update(
            centre_ground_distance_m=float(location.ground_distance_m[0]),
            centre_slant_distance_m=float(location.slant_distance_m[0]),
            centre_camera_to_object_angle_deg=float(location.camera_to_object_angle_deg[0]),
            centre_pixel_across_m=float(across[0]),
            centre_pixel_along_m=float(along[0]),
            centre_pixel_area_m2=float(camera.pixel_footprint_m2(centre_px)[0]),
        )
        targets = {}
        for key, obj in STANDARD_OBJECTS.items():
            smallest, largest = apparent_size_px(camera, obj, centre_ned)
            targets[key] = {"name": obj.name, "smallest_px": smallest, "largest_px": largest}
        report["targets_at_centre"] = targets
    return report
