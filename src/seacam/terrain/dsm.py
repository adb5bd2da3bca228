"""The Digital Surface Model record: a height grid in a metric projected CRS, and its drawn surface.

A :class:`Dsm` is a (rows, cols) float32 height grid (metres above the sea, NaN where the
source had no data) with its rasterio ``transform`` (cell edges) and a projected ``crs``
in metres. Files are read and written by :mod:`seacam.terrain.raster_io` (geographic or
non-metric sources are reprojected there, so every DSM seacam works with is metric),
resampled coarser or into another CRS by :mod:`seacam.terrain.resample`; the terrain the
values stand for is :meth:`Dsm.drawn` (:func:`refine_dsm`, on the spline maths of
:mod:`seacam.terrain.dsm_surface`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import affine
import numpy as np
import pyproj
from scipy import ndimage

from seacam.errors import BadInputError
from seacam.geometry import geodetic_to_crs
from seacam.terrain.dsm_surface import SURFACES, bilinear_at, refined_grid
from seacam.validate import finite

__all__ = ["Dsm", "refine_dsm", "edge_xy", "MAX_REFINED_CELLS"]

# The refined grid is 4 bytes a cell (kept, cached on the DSM); making it needs ~50 bytes a
# coarse cell more for a while (float64 coefficients and filter passes, nodata indices):
# at the limit, 0.6 GB kept and ~2 GB at the peak.
MAX_REFINED_CELLS = 150_000_000


@dataclass(frozen=True)
class Dsm:
    """A height grid in a projected CRS.

    Attributes
    ----------
    heights_m : (rows, cols) float32
        Surface heights above the sea, metres; NaN where there is no data. Row 0 is the
        grid's first row of ``transform`` (north for north-up grids).
    transform : affine.Affine
        Grid (col, row) of cell *edges* -> (x, y) in ``crs``, metres.
    crs : pyproj.CRS
        A projected CRS in metres (UTM etc.).
    source : str
        Where the grid came from (file name or generator description).
    surface : "area" | "point" | "bilinear"
        How the terrain between the values is drawn. "area": each value is the mean height
        of a smooth surface over its cell (GDAL's default ``AREA_OR_POINT=Area``; a DSM made
        by averaging); "point": the height of a smooth surface at the cell's centre (SRTM
        tiles, ``AREA_OR_POINT=Point``); for both the surface is reconstructed as a cubic
        spline (:meth:`drawn`). "bilinear": the values ARE the surface's vertices, drawn
        bilinear between them (generated scenes, refined grids).
    """

    heights_m: np.ndarray
    transform: affine.Affine
    crs: pyproj.CRS
    source: str = "<memory>"
    surface: str = "area"

    def __post_init__(self):
        heights = np.asarray(self.heights_m)
        if heights.ndim != 2 or min(heights.shape) < 2:
            raise BadInputError("heights_m", f"must be a 2-D grid of at least 2x2, got {heights.shape}",
                                self.source)
        if heights.dtype != np.float32 or not heights.flags.c_contiguous:
            heights = np.ascontiguousarray(heights, dtype=np.float32)
        object.__setattr__(self, "heights_m", heights)
        crs = pyproj.CRS.from_user_input(self.crs)
        if not crs.is_projected:
            raise BadInputError("crs", f"must be projected (metres), got {crs.to_string()}", self.source)
        unit = crs.axis_info[0]
        if unit.unit_conversion_factor != 1.0:
            raise BadInputError("crs", f"must be in metres, got {unit.unit_name} ({crs.to_string()}; "
                                "read_dsm reprojects such grids)", self.source)
        object.__setattr__(self, "crs", crs)
        if self.surface not in SURFACES:
            raise BadInputError("surface", f"must be one of {', '.join(SURFACES)}, got {self.surface!r}",
                                self.source)
        coefficients = tuple(self.transform)[:6]
        if self.transform.b != 0 or self.transform.d != 0:
            raise BadInputError("transform", f"must be north-up (no rotation), got {coefficients}", self.source)
        if not (all(map(math.isfinite, coefficients)) and self.transform.a != 0 and self.transform.e != 0):
            raise BadInputError("transform", f"must be finite with cells of non-zero size, got {coefficients}",
                                self.source)

    # ------------------------------------------------------------------ geometry
    @property
    def shape(self) -> tuple[int, int]:
        return self.heights_m.shape

    @property
    def cell_size_xy_m(self) -> tuple[float, float]:
        """(width, height) of a cell in CRS units (metres)."""
        return abs(self.transform.a), abs(self.transform.e)

    @property
    def cell_size_m(self) -> float:
        """The smaller side of a cell, metres."""
        return min(self.cell_size_xy_m)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(left, bottom, right, top) of the grid's outer cell edges in ``crs``."""
        rows, cols = self.shape
        x0, y0 = edge_xy(self.transform, 0, 0)
        x1, y1 = edge_xy(self.transform, cols, rows)
        return min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1)

    def xy_of(self, row, col) -> tuple[np.ndarray, np.ndarray]:
        """Cell-centre (x, y) in ``crs`` of (fractional) row/col indices."""
        row = np.asarray(row, dtype=np.float64)
        col = np.asarray(col, dtype=np.float64)
        t = self.transform
        return t.c + (col + 0.5) * t.a, t.f + (row + 0.5) * t.e

    def rowcol_of(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Fractional (row, col) indices, cell centres at integers, of (x, y) in ``crs``."""
        t = self.transform
        col = (np.asarray(x, dtype=np.float64) - t.c) / t.a - 0.5
        row = (np.asarray(y, dtype=np.float64) - t.f) / t.e - 0.5
        return row, col

    def sample_bilinear(self, x, y) -> np.ndarray:
        """Heights at (x, y) in ``crs`` by bilinear interpolation between cell centres.

        NaN outside the grid of cell centres and where a neighbouring cell has no data.
        """
        row, col = self.rowcol_of(x, y)
        shape = np.broadcast(row, col).shape
        row, col = np.broadcast_arrays(row, col)
        out = bilinear_at(self.heights_m, np.ravel(row).astype(np.float64),
                             np.ravel(col).astype(np.float64))
        return out.reshape(shape)

    def position_xy(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """A geodetic position's (x, y) in the DSM's CRS; BadInputError if outside the grid."""
        lat = finite("lat_deg", lat_deg)
        lon = finite("lon_deg", lon_deg)
        x, y = geodetic_to_crs(lat, lon, self.crs)
        x, y = float(x), float(y)
        row, col = self.rowcol_of(x, y)
        rows, cols = self.shape
        if not (0.0 <= row <= rows - 1 and 0.0 <= col <= cols - 1):
            left, bottom, right, top = self.bounds
            raise BadInputError(
                "position", f"({lat:.6f}, {lon:.6f}) lies outside the DSM "
                f"(x={x:.0f}, y={y:.0f} not in [{left:.0f}, {right:.0f}] x [{bottom:.0f}, {top:.0f}] "
                f"of {self.crs.to_string()})", self.source)
        return x, y

    def block_max_m(self) -> np.ndarray:
        """(ceil(rows / 8), ceil(cols / 8)) float32: the highest height within the 3 x 3
        blocks of 8 x 8 cells around each block (-inf where there are no data), so any point
        within 7 cells of a block bounds its surroundings. Cached on the object."""
        cached = self.__dict__.get("_block_max")
        if cached is None:
            rows, cols = self.shape
            nbr, nbc = -(-rows // 8), -(-cols // 8)
            padded = np.full((nbr * 8, nbc * 8), -np.inf, dtype=np.float32)
            padded[:rows, :cols] = np.where(np.isfinite(self.heights_m), self.heights_m, -np.inf)
            blocks = padded.reshape(nbr, 8, nbc, 8).max(axis=(1, 3))
            cached = ndimage.maximum_filter(blocks, size=3, mode="constant", cval=-np.inf)
            object.__setattr__(self, "_block_max", cached)
        return cached

    def max_height_m(self) -> float:
        """Highest surface in the grid (0 for an all-sea or all-nodata grid). Cached."""
        cached = self.__dict__.get("_max_height")
        if cached is None:
            highest = float(np.nanmax(self.block_max_m()))
            cached = max(0.0, highest) if math.isfinite(highest) else 0.0
            object.__setattr__(self, "_max_height", cached)
        return cached

    def roughness_at_m(self, row, col) -> np.ndarray:
        """The relief the grid shows at its own scale around cells (row, col) (integer
        arrays, clipped to the grid), metres: the RMS over the 3 x 3 cells around each of
        the discrete Laplacian of the heights (edges repeated, nodata replaced by the median
        of the 5 x 5 window; 0 where it has no data). A crest's height between the values
        is least certain where it is largest: terrain is roughly self-affine, so the detail
        a grid misses scales with the detail it shows. Computed from the windows alone."""
        row = np.asarray(row, dtype=np.intp).ravel()
        col = np.asarray(col, dtype=np.intp).ravel()
        rows, cols = self.shape
        offsets = np.arange(-2, 3)
        r = np.clip(row[:, None, None] + offsets[None, :, None], 0, rows - 1)
        c = np.clip(col[:, None, None] + offsets[None, None, :], 0, cols - 1)
        window = self.heights_m[r, c].astype(np.float64)  # (n, 5, 5)
        missing = ~np.isfinite(window)
        if missing.any():
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-nodata windows
                fill = np.nanmedian(np.where(missing, np.nan, window), axis=(1, 2))
            window = np.where(missing, np.nan_to_num(fill, nan=0.0)[:, None, None], window)
        laplacian = (window[:, :-2, 1:-1] + window[:, 2:, 1:-1] + window[:, 1:-1, :-2]
                     + window[:, 1:-1, 2:] - 4.0 * window[:, 1:-1, 1:-1])  # (n, 3, 3)
        return np.sqrt(np.mean(laplacian ** 2, axis=(1, 2)))

    def drawn(self) -> "Dsm":
        """The DSM whose bilinear surface is the terrain: itself when ``surface`` is
        "bilinear", else its cubic-spline reconstruction sampled twice as finely
        (:func:`refine_dsm`), or at its own cell centres when twice as finely would exceed
        ``MAX_REFINED_CELLS``. Cached on the object, so ``heights_m`` must not be changed
        in place afterwards."""
        if self.surface == "bilinear":
            return self
        cached = self.__dict__.get("_drawn")
        if cached is None:
            rows, cols = self.shape
            cached = refine_dsm(self, 2 if 4 * rows * cols <= MAX_REFINED_CELLS else 1)
            object.__setattr__(self, "_drawn", cached)
        return cached

    def with_surface(self, surface: str) -> "Dsm":
        """The same grid with another ``surface`` (what its values are)."""
        return Dsm(self.heights_m, self.transform, self.crs, self.source, surface=surface)


def edge_xy(transform: affine.Affine, col, row) -> tuple:
    """(x, y) of (col, row) positions in cell-edge coordinates (0, 0 = the grid's outer
    corner) of a grid ``transform``; scalars or arrays."""
    return transform.c + col * transform.a + row * transform.b, transform.f + col * transform.d + row * transform.e


def refine_dsm(dsm: Dsm, factor: int = 2, surface: str | None = None) -> Dsm:
    """A DSM ``factor`` times finer sampling the cubic-spline surface of ``dsm``
    (:func:`seacam.terrain.dsm_surface.refined_grid`).

    Parameters
    ----------
    dsm : Dsm
    factor : int
        Fine cells per coarse cell along each axis (1: the surface at the cell centres,
        i.e. the values themselves for point heights).
    surface : "area" | "point" | None
        What the values are (:class:`Dsm`); None: ``dsm.surface``. A "bilinear" DSM is
        returned unchanged (its bilinear surface is already the terrain).

    Returns
    -------
    Dsm
        Same CRS and outer edges, cells ``factor`` times smaller, ``surface="bilinear"``.
    """
    if int(factor) != factor or factor < 1:
        raise BadInputError("factor", f"must be a positive integer, got {factor!r}")
    factor = int(factor)
    surface = dsm.surface if surface is None else surface
    if surface not in SURFACES:
        raise BadInputError("surface", f"must be one of {', '.join(SURFACES)}, got {surface!r}")
    if surface == "bilinear" or (factor == 1 and surface == "point"):
        return dsm if dsm.surface == "bilinear" else dsm.with_surface("bilinear")
    rows, cols = dsm.shape
    n_fine = rows * cols * factor * factor
    if factor > 1 and n_fine > MAX_REFINED_CELLS:
        raise BadInputError("dsm", f"{rows} x {cols} cells refined {factor} x would be {n_fine:,} cells "
                            f"(at most {MAX_REFINED_CELLS:,}): crop it to the area in view, or draw it "
                            "bilinear (--dsm-surface bilinear)", dsm.source)
    fine = refined_grid(dsm.heights_m, surface, factor, dsm.source)
    t = dsm.transform
    transform = affine.Affine(t.a / factor, 0.0, t.c, 0.0, t.e / factor, t.f)
    return Dsm(fine, transform, dsm.crs, f"{dsm.source} (cubic {surface} surface, x{factor})",
               surface="bilinear")
