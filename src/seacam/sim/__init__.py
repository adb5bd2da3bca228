"""Scene simulator: what a given camera would see of a given scene, with exact ground truth.

``SensorModel`` (blur, noise, quantisation, lens distortion) is shared by every scene;
``SkylineRenderer`` / ``render_skyline_photo`` render photos of a DSM's skyline.
"""

from seacam.sim.sensor import SensorModel
from seacam.sim.skyline import (
    RenderedPhoto,
    SkylineRenderer,
    SkylineScene,
    render_skyline_photo,
    skyline_rows,
)

__all__ = ["SensorModel", "RenderedPhoto", "SkylineRenderer", "SkylineScene", "render_skyline_photo",
           "skyline_rows"]
