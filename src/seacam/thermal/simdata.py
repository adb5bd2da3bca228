"""Simulated thermal flights (``seacam sim render thermal-flight``) as inputs with known
truth: the pose table of a rendered sequence and the true class of each detection.

The chapter-6 aircraft circles and has its objects in view on about a tenth of its
frames; :func:`render_windows` renders only the passes over them (each frame renders to
the same bytes alone or in a sequence, :mod:`seacam.sim.render`), each pass with a few
lead-in frames for the background model, in the folder layout of ``seacam sim render``.
"""

from __future__ import annotations

from pathlib import Path

from seacam.io.poses import POSE_COLUMNS
from seacam.sim import read_frame_truth

__all__ = ["truth_pose_rows", "match_truth", "sim_frames", "labelled_objects", "POSE_COLUMNS", "view_windows",
           "render_windows"]


def view_windows(scene, frames: int, lead_frames: int = 10) -> list[tuple[int, int]]:
    """The passes over the objects among frames 0..frames-1: (first, last) inclusive runs
    of frames where some object lies wholly inside the image (from the geometry, nothing
    rendered), each started ``lead_frames`` earlier."""
    import numpy as np

    from seacam.sim.frame import object_views
    from seacam.sim.scene import sea_point_ned

    width, height = scene.camera.intrinsics.width, scene.camera.intrinsics.height
    inside = []
    for index in range(frames):
        time_s = scene.frame_time_s(index)
        camera = scene.camera_at(time_s, index)
        # the silhouettes only where some object's foot is near the image (a boat's length)
        feet = np.array([sea_point_ned(*o.foot_ne(time_s), 0.0, scene.radius_m) for o in scene.objects])
        uv = camera.project_ned(feet) if len(feet) else np.empty((0, 2))
        near = np.isfinite(uv).all(axis=1) & (uv[:, 0] > -100) & (uv[:, 0] < width + 100) & (uv[:, 1] > -100) \
            & (uv[:, 1] < height + 100)
        if not near.any():
            inside.append(False)
            continue
        views = object_views(scene, camera, time_s)
        inside.append(any(v.outline is not None and v.outline.bounds[0] >= 0 and v.outline.bounds[1] >= 0
                          and v.outline.bounds[2] < width and v.outline.bounds[3] < height for v in views))
    windows, start = [], None
    for index, flag in enumerate(inside + [False]):
        if flag and start is None:
            start = index
        elif not flag and start is not None:
            first = max(0, start - lead_frames, windows[-1][1] + 1 if windows else 0)
            windows.append((first, index - 1))
            start = None
    return windows


def render_windows(scene, seed: int, windows, out: Path) -> list[Path]:
    """Render the frames of ``windows`` ((first, last) inclusive) of ``scene`` with
    ``seed`` into ``out/pass_K/`` (image, label mask, truth JSON per frame, named as
    ``seacam sim render`` names them); frames already there are kept. The pass folders."""
    import cv2

    from seacam.io import atomic_write_bytes, atomic_write_text, dumps_json
    from seacam.sim.render import SceneRenderer
    from seacam.sim.truth import frame_names, frame_truth

    renderer, folders = None, []
    for k, (first, last) in enumerate(windows):
        folder = Path(out) / f"pass_{k:03d}"
        for index in range(first, last + 1):
            image_name, truth_name, labels_name = frame_names(index)
            if (folder / truth_name).is_file():
                continue
            renderer = renderer or SceneRenderer(scene, seed)
            frame = renderer.render(index)
            atomic_write_bytes(folder / image_name, cv2.imencode(".png", frame.image)[1].tobytes())
            atomic_write_bytes(folder / labels_name, cv2.imencode(".png", frame.labels)[1].tobytes())
            atomic_write_text(folder / truth_name, dumps_json(frame_truth(scene, index, frame, image_name,
                                                                          labels_name), indent=1))
        folders.append(folder)
    return folders


def sim_frames(folder: Path) -> list:
    """The rendered frames of a sequence folder (its label images left out)."""
    from seacam.io.frames import collect_frames

    return [f for f in collect_frames([folder]) if not f.name.endswith("_labels.png")]


def labelled_objects(frames, poses, spec, normalisation, config, min_visible: float = 0.99) -> dict:
    """Run the detector through rendered ``frames`` in order and label each detection with
    its true class. Returns ``rows`` (dataset label rows), ``chips8``, ``chips16``,
    ``found`` and ``total`` per class (truth objects wholly inside the image and at least
    ``min_visible`` unhidden, found when a detection lies on them; the truth's
    visible fraction is of the part inside the image, so an object cut by the edge has
    1.0) and ``false`` (detections on no object). One row per object and frame: of
    several blobs on one object, the largest."""
    from seacam.geometry.poses import camera_from_pose
    from seacam.thermal.detect import Detector
    from seacam.thermal.frames import load_thermal
    from seacam.thermal.pipeline import frame_objects

    detector = Detector(config.detector)
    rows, chips8, chips16 = [], [], []
    found: dict = {}
    total: dict = {}
    false = 0
    for frame in frames:
        truth = read_frame_truth(frame.path.with_suffix(".json"))
        camera = camera_from_pose(spec, poses.for_frame(frame.name, frame.time_s))
        objects, _, _ = frame_objects(detector, load_thermal(frame), normalisation, camera, config.chips)
        matches = match_truth(truth.objects, [o["blob"].centre_px for o in objects])
        for k, o in enumerate(truth.objects):
            u0, v0, u1, v1 = o["box_px"]
            inside = u0 >= -0.5 and v0 >= -0.5 and u1 <= camera.intrinsics.width - 0.5 \
                and v1 <= camera.intrinsics.height - 0.5
            if inside and o["visible_fraction"] >= min_visible:
                total[o.cls] = total.get(o.cls, 0) + 1
                found[o.cls] = found.get(o.cls, 0) + int(k in matches)
        largest = {}  # a boat's hot engine and cabin may be two blobs: its chip is the larger
        for i, k in enumerate(matches):
            if k is not None and (k not in largest or objects[i]["blob"].area_px > objects[largest[k]]["blob"].area_px):
                largest[k] = i
        for i, (item, k) in enumerate(zip(objects, matches)):
            if k is None:
                false += 1
                continue
            if largest[k] != i:
                continue
            g = item["geometry"]
            rows.append({"chip": f"{Path(frame.name).stem}_{i}", "label": truth.objects[k].cls,
                         "auto_label": None, "area_m2": g.area_m2, "frame": frame.name,
                         "u_px": item["blob"].centre_px[0], "v_px": item["blob"].centre_px[1],
                         "lat_deg": g.lat_deg, "lon_deg": g.lon_deg, "distance_m": g.distance_m,
                         "angle_deg": g.angle_deg})
            chips8.append(item["chip8"])
            chips16.append(item["chip16"])
    return {"rows": rows, "chips8": chips8, "chips16": chips16, "found": found, "total": total, "false": false}


def truth_pose_rows(frames) -> list[list]:
    """Pose-table rows of rendered frames (``seacam.io.frames.Frame``), from the truth
    JSON beside each image."""
    rows = []
    for frame in frames:
        truth = read_frame_truth(frame.path.with_suffix(".json"))
        pose = truth["pose"]
        rows.append([frame.name, truth["time_s"], pose["lat_deg"], pose["lon_deg"], pose["alt_m"],
                     pose["roll_deg"], pose["pitch_deg"], pose["yaw_deg"]])
    return rows


def match_truth(truth_objects, centres_px, margin_px: float = 2.0) -> list[int | None]:
    """For each detection centre (u, v), the index of the truth object whose box (grown
    by ``margin_px``) holds it, the nearest box centre where several do; None if none."""
    matches = []
    for u, v in centres_px:
        best, best_d = None, None
        for k, o in enumerate(truth_objects):
            u0, v0, u1, v1 = o["box_px"]
            if u0 - margin_px <= u <= u1 + margin_px and v0 - margin_px <= v <= v1 + margin_px:
                d = (u - (u0 + u1) / 2) ** 2 + (v - (v0 + v1) / 2) ** 2
                if best_d is None or d < best_d:
                    best, best_d = k, d
        matches.append(best)
    return matches
