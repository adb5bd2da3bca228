"""Scene simulator: what a given camera would see of a given scene, with exact ground truth.

``SensorModel`` (blur, noise, quantisation, lens distortion) is shared by every scene;
``SkylineRenderer`` / ``render_skyline_photo`` render photos of a DSM's skyline; sea
scenes (docs/sim.md): ``load_scene`` / ``parse_scene`` -> ``SeaScene``, rendered by
``SceneRenderer`` (visible or thermal) or to a folder by ``render_sequence`` (on the batch runner); their
truth read back by ``read_frame_truth`` and ``read_coco``.
"""

from seacam.sim.render import SceneRenderer
from seacam.sim.scene import SeaScene
from seacam.sim.scene_file import load_scene, parse_scene, scene_names
from seacam.sim.sensor import SensorModel
from seacam.sim.sequence import render_sequence
from seacam.sim.skyline import (
    RenderedPhoto,
    SkylineRenderer,
    SkylineScene,
    render_skyline_photo,
    skyline_rows,
)
from seacam.sim.truth import read_coco, read_frame_truth

__all__ = ["SensorModel", "RenderedPhoto", "SkylineRenderer", "SkylineScene", "render_skyline_photo",
           "skyline_rows", "SceneRenderer", "SeaScene", "load_scene", "parse_scene", "scene_names",
           "render_sequence", "read_frame_truth", "read_coco"]
