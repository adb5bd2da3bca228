"""Terrain shared by the simulator and the capabilities: Digital Surface Models (reading,
generating, resampling) and what a DSM hides from a viewpoint (skyline elements, thesis
3.2.1). It stands on `seacam.geometry` and below `seacam.sim` and `seacam.attitude`."""

from seacam.terrain.dsm import Dsm, downsample, read_dsm, write_dsm
from seacam.terrain.dsm_generate import generate_dsm
from seacam.terrain.dsm_surface import refine_dsm
from seacam.terrain.skyline_cache import SkylineElementsCache
from seacam.terrain.skyline_elements import SkylineConfig, SkylineElements, skyline_elements

__all__ = [
    "Dsm", "downsample", "read_dsm", "write_dsm", "generate_dsm", "refine_dsm",
    "SkylineConfig", "SkylineElements", "SkylineElementsCache", "skyline_elements",
]
