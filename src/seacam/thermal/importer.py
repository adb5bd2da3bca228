"""Labelled thermal images from elsewhere as a chip dataset: COCO-style boxes plus a
per-image pose table (altitude, camera pitch), e.g. HIT-UAV (Suo et al. 2023), whose
file names ``DAYNIGHT_ALTITUDE_CAMERAANGLE_x_FRAME`` give the pose.

A box's observed area is the footprint of its centre pixel times the box's pixel count
(6.2.3 with the box for the boundary, the only outline COCO boxes give); its chip is cut
as a detection's (:mod:`seacam.thermal.chips`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from seacam.errors import BadInputError
from seacam.geometry import CameraSpec
from seacam.geometry.poses import camera_from_pose
from seacam.io.frames import check_image_file
from seacam.io.images import read_image
from seacam.io.poses import PoseTable
from seacam.thermal.chips import ChipConfig, auto_label, chip_side_px, cut_chip
from seacam.thermal.objects import object_geometry

__all__ = ["import_coco", "coco_ground_pixels_m", "hituav_pose_rows", "IGNORED_CATEGORIES"]

IGNORED_CATEGORIES = ("DontCare",)


def _read_coco(path: Path) -> dict:
    try:
        record = json.loads(Path(path).read_text())
    except (OSError, ValueError) as error:
        raise BadInputError("--coco", f"not a readable COCO JSON file ({error})", str(path)) from None
    annotations = record.get("annotations", record.get("annotation"))  # HIT-UAV says "annotation"
    if not isinstance(annotations, list) or "images" not in record or "categories" not in record:
        raise BadInputError("--coco", "needs images, categories and annotations", str(path))
    return {**record, "annotations": annotations}


def _boxes(record: dict, images: Path, poses: PoseTable, spec: CameraSpec, classes: list[str]):
    """Per image with boxes of ``classes``: (file name, path, camera, [(annotation, centre
    (u, v) px, geometry)]); boxes whose centre misses the ground are left out."""
    categories = {c["id"]: c["name"] for c in record["categories"]}
    by_image: dict = {}
    for a in record["annotations"]:
        by_image.setdefault(a["image_id"], []).append(a)
    for image in sorted(record["images"], key=lambda i: i["id"]):
        name = image.get("file_name", image.get("filename"))
        boxes = [a for a in by_image.get(image["id"], []) if categories.get(a["category_id"]) in classes]
        if not boxes:
            continue
        try:
            pose = poses.for_name(name)
        except BadInputError as error:
            raise BadInputError("--poses", f"has no pose for image {name} ({error.problem})", poses.source) from None
        camera = camera_from_pose(spec, pose)
        located = []
        for a in boxes:
            x, y, w, h = (float(v) for v in a["bbox"])
            if not (w > 0 and h > 0):
                continue
            us, vs = np.meshgrid(np.arange(int(x), int(np.ceil(x + w))), np.arange(int(y), int(np.ceil(y + h))))
            geometry = object_geometry(camera, np.column_stack([us.ravel(), vs.ravel()]).astype(float))
            if geometry is not None:
                located.append((a, (x + w / 2.0 - 0.5, y + h / 2.0 - 0.5), geometry))
        yield name, Path(images) / name, camera, located


def _classes(record: dict) -> list[str]:
    return [c["name"] for c in sorted(record["categories"], key=lambda c: c["id"])
            if c["name"] not in IGNORED_CATEGORIES]


def coco_ground_pixels_m(coco_path: Path, images: Path, poses: PoseTable, spec: CameraSpec) -> np.ndarray:
    """The ground size (m) of each box's centre pixel, in :func:`import_coco`'s order, from
    the poses alone (no image is read): what chip size keeps the camera's resolution
    (:func:`seacam.thermal.chips.resolving_input_px`)."""
    record = _read_coco(coco_path)
    return np.array([g.pixel_m for _, _, _, located in _boxes(record, images, poses, spec, _classes(record))
                     for _, _, g in located], float)


def import_coco(coco_path: Path, images: Path, poses: PoseTable, spec: CameraSpec,
                config: ChipConfig = ChipConfig()) -> tuple[list[dict], list[np.ndarray], list[str]]:
    """(label rows, 8-bit chips, classes) of every box of a COCO file whose image is in
    ``images`` (categories in :data:`IGNORED_CATEGORIES` left out)."""
    record = _read_coco(coco_path)
    categories = {c["id"]: c["name"] for c in record["categories"]}
    classes = _classes(record)
    rows, chips = [], []
    for name, path, camera, located in _boxes(record, images, poses, spec, classes):
        check_image_file(path)
        picture = read_image(path)
        grey = picture if picture.ndim == 2 else picture[..., :3].mean(axis=2).round().astype(picture.dtype)
        if grey.shape != (camera.intrinsics.height, camera.intrinsics.width):
            raise BadInputError("--camera", f"is {camera.intrinsics.width} x {camera.intrinsics.height} px, "
                                f"image {name} {grey.shape[1]} x {grey.shape[0]}")
        for a, centre, geometry in located:
            chips.append(cut_chip(grey, centre, chip_side_px(geometry.pixel_m, config), config.input_px))
            rows.append({"chip": f"{Path(name).stem}_{a['id']}", "label": categories[a["category_id"]],
                         "auto_label": auto_label(geometry.area_m2), "area_m2": geometry.area_m2, "frame": name,
                         "u_px": centre[0], "v_px": centre[1], "lat_deg": geometry.lat_deg,
                         "lon_deg": geometry.lon_deg, "distance_m": geometry.distance_m,
                         "angle_deg": geometry.angle_deg})
    if not rows:
        raise BadInputError("--coco", "no boxes of known images", str(coco_path))
    return rows, chips, classes


def hituav_pose_rows(names, lat_deg: float = 0.0, lon_deg: float = 0.0) -> list[list]:
    """Pose-table rows (``seacam.io.poses.POSE_COLUMNS``) from HIT-UAV file names
    ``DAYNIGHT_ALTITUDE_CAMERAANGLE_x_FRAME.jpg``: altitude in metres, the camera angle
    below the horizon in degrees (90: nadir); the position is not in the names (give it)."""
    rows = []
    for name in names:
        parts = Path(name).stem.split("_")
        try:
            altitude, angle = float(parts[1]), float(parts[2])
        except (IndexError, ValueError):
            raise BadInputError("file", "not a HIT-UAV name DAYNIGHT_ALTITUDE_ANGLE_x_FRAME", str(name)) from None
        rows.append([Path(name).name, None, lat_deg, lon_deg, altitude, 0.0, -angle, 0.0])
    return rows
