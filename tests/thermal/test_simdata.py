"""The chapter-6 thermal flight as truth: its passes over the objects and the GMM stage
finding all four classes there, the sunlit buoy included (thesis table 5.5)."""

import numpy as np

from seacam.geometry import load_camera
from seacam.io.poses import Pose, PoseTable
from seacam.sim.scene_file import load_scene
from seacam.thermal.frames import load_thermal, normalisation_of
from seacam.thermal.pipeline import PipelineConfig
from seacam.thermal.simdata import labelled_objects, render_windows, sim_frames, truth_pose_rows, view_windows


def test_passes_are_where_the_objects_are_wholly_in_view():
    scene = load_scene("thermal-flight")
    windows = view_windows(scene, 120, lead_frames=5)
    assert windows == [(0, 68)]  # the first pass starts over the objects; the lap takes ~785 frames
    width = scene.camera.intrinsics.width
    from seacam.sim.frame import object_views

    for index in (windows[0][1] + 1, windows[0][1] + 10):  # after the pass: nothing wholly inside
        views = object_views(scene, scene.camera_at(scene.frame_time_s(index), index), scene.frame_time_s(index))
        assert not any(v.outline.bounds[0] >= 0 and v.outline.bounds[2] < width and v.outline.bounds[1] >= 0
                       and v.outline.bounds[3] < scene.camera.intrinsics.height for v in views)


def test_all_four_classes_are_found_in_a_pass(tmp_path):
    scene = load_scene("thermal-flight")
    folder = render_windows(scene, 6, [(8, 19)], tmp_path)[0]
    frames = sim_frames(folder)
    rows = truth_pose_rows(frames)
    poses = PoseTable(tuple(Pose(r[0], r[1], r[2], r[3], r[4], (r[5], r[6], r[7])) for r in rows))
    result = labelled_objects(frames, poses, load_camera("flir-tau2-19mm"),
                              normalisation_of(load_thermal(f) for f in frames), PipelineConfig())
    assert result["total"]["buoy"] >= 10 and set(result["total"]) == {"boat", "pallet", "person", "buoy"}
    assert result["found"] == result["total"] and result["false"] == 0
    labels = [r["label"] for r in result["rows"]]
    assert labels.count("buoy") == result["total"]["buoy"]  # one chip per object and frame
    buoy_areas = np.array([r["area_m2"] for r in result["rows"] if r["label"] == "buoy"])
    assert 0.28 < np.median(buoy_areas) < 1.0  # 0.28 m^2 true, biased up by blur (thesis 6.2.3)
