"""Terrain shared by the simulator and the capabilities: Digital Surface Models and what a
DSM hides from a viewpoint (skyline elements, thesis 3.2.1). It stands on `seacam.geometry`
and below `seacam.sim` and `seacam.attitude`.

Modules by role: `raster_io` (the only code that opens raster files: GeoTIFF, SRTM .hgt),
`dsm` (the `Dsm` record and its drawn surface), `dsm_surface` (the spline maths of that
surface, on arrays), `resample` (coarser grids, other CRSs), `dsm_generate` (fractal test
scenes), `ray_march` (the compiled march along a profile, shared with the skyline
renderer of `seacam.sim`), `skyline_elements` and `skyline_cache`.
"""

from seacam.terrain.dsm import Dsm, refine_dsm
from seacam.terrain.dsm_generate import generate_dsm
from seacam.terrain.raster_io import read_dsm, write_dsm
from seacam.terrain.resample import downsample
from seacam.terrain.skyline_cache import SkylineElementsCache
from seacam.terrain.skyline_elements import SkylineConfig, SkylineElements, skyline_elements

__all__ = [
    "Dsm", "downsample", "read_dsm", "write_dsm", "generate_dsm", "refine_dsm",
    "SkylineConfig", "SkylineElements", "SkylineElementsCache", "skyline_elements",
]
