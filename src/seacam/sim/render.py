"""One renderer for a sea scene: visible or thermal by the scene's camera.

Every random draw comes from the seed: the sea's phases from (seed, "waves"), each
frame's sensor noise from (seed, frame index), so any frame renders to the same bytes
alone or in a sequence, which is what lets a long render resume.
"""

from __future__ import annotations

import numpy as np

from seacam.sim.scene import SeaScene
from seacam.sim.thermal import _cloud_tile, fixed_pattern, render_thermal, scene_cloud_threshold
from seacam.sim.video import compress
from seacam.sim.visible import RenderedFrame, render_visible
from seacam.sim.waves import WaveField, WaveSpectrum

__all__ = ["SceneRenderer"]


class SceneRenderer:
    """Renders frames of one scene with one seed."""

    def __init__(self, scene: SeaScene, seed: int | None = None):
        self.scene = scene
        self.seed = scene.seed if seed is None else int(seed)
        sea = scene.sea
        wind_to = np.radians(sea.wind_from_deg + 180.0)
        spectrum = WaveSpectrum(sea.wind_speed_mps, sea.fetch_m, float(wind_to), sea.significant_wave_height_m)
        camera = scene.camera_at(scene.frame_time_s(0), 0)
        # the finest wave a pixel resolves: the ground size of a pixel straight below
        fine_cell = max(camera.altitude_m / camera.intrinsics.fy, 0.01)
        self.waves = WaveField(spectrum, np.random.default_rng([self.seed, 1]), fine_cell_m=fine_cell)
        k = scene.camera.intrinsics
        self._pattern = fixed_pattern(k.width, k.height, self.seed) if scene.kind == "thermal" else None
        self._clouds = _cloud_tile(self.seed) if scene.kind == "thermal" else None
        # its threshold once a scene, not each frame (a quantile of 65536 cells)
        self._cloud_threshold = scene_cloud_threshold(scene, self._clouds) if scene.kind == "thermal" else None

    def render(self, index: int, motion: bool = True) -> RenderedFrame:
        """Frame ``index`` (0-based) with its truth."""
        rng = np.random.default_rng([self.seed, 2, int(index)])
        if self.scene.kind == "thermal":
            frame = render_thermal(self.scene, index, self.waves, rng, motion, self._pattern, self._clouds,
                                   self._cloud_threshold)
        else:
            frame = render_visible(self.scene, index, self.waves, rng, motion)
        frame.image = compress(frame.image, self.scene.compression)  # hook: seacam.sim.video
        return frame
