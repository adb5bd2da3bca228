"""Simulated thermal flights (``seacam sim render thermal-flight``) as inputs with known
truth: the pose table of a rendered sequence and the true class of each detection."""

from __future__ import annotations

from pathlib import Path

from seacam.io.poses import POSE_COLUMNS
from seacam.sim import read_frame_truth

__all__ = ["truth_pose_rows", "match_truth", "sim_frames", "labelled_objects", "POSE_COLUMNS"]


def sim_frames(folder: Path) -> list:
    """The rendered frames of a sequence folder (its label images left out)."""
    from seacam.io.frames import collect_frames

    return [f for f in collect_frames([folder]) if not f.name.endswith("_labels.png")]


def labelled_objects(frames, poses, spec, normalisation, config, min_visible: float = 0.99) -> dict:
    """Run the detector through rendered ``frames`` in order and label each detection with
    its true class. Returns ``rows`` (dataset label rows), ``chips8``, ``chips16``,
    ``found`` and ``total`` per class (truth objects at least ``min_visible`` in view,
    found when a detection lies on them) and ``false`` (detections on no object)."""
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
            if o["visible_fraction"] >= min_visible:
                total[o.cls] = total.get(o.cls, 0) + 1
                found[o.cls] = found.get(o.cls, 0) + int(k in matches)
        for i, (item, k) in enumerate(zip(objects, matches)):
            if k is None:
                false += 1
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
