"""Digital Surface Models: a height grid in a projected CRS, read from GeoTIFFs or SRTM tiles.

A :class:`Dsm` is a (rows, cols) float32 height grid (metres above the sea, NaN where the
source had no data) with its rasterio ``transform`` (cell edges) and a projected ``crs``.
Geographic sources (SRTM ``.hgt`` tiles, lat/lon GeoTIFFs) are reprojected on load to the
local UTM zone, bilinear, with square cells as fine as the finer native spacing, so every
DSM seacam works with is metric. I/O lives only in :func:`read_dsm` and :func:`write_dsm`.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import affine
import numpy as np
import pyproj
import rasterio
from numba import njit

from seacam.errors import BadInputError
from seacam.geometry import geodetic_to_crs, utm_crs_for
from seacam.validate import finite

__all__ = ["Dsm", "read_dsm", "write_dsm", "downsample", "reproject_dsm", "SURFACES"]

SURFACES = ("area", "point", "bilinear")
_SURFACE_TAG = "SEACAM_SURFACE"
_HGT_NAME = re.compile(r"^([NS])(\d{2})([EW])(\d{3})$", re.IGNORECASE)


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
        A projected CRS (UTM etc.).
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
        object.__setattr__(self, "crs", crs)
        if self.surface not in SURFACES:
            raise BadInputError("surface", f"must be one of {', '.join(SURFACES)}, got {self.surface!r}",
                                self.source)
        if self.transform.b != 0 or self.transform.d != 0:
            raise BadInputError("transform", f"must be north-up (no rotation), got {tuple(self.transform)[:6]}",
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
        x0, y0 = _corner(self.transform, 0, 0)
        x1, y1 = _corner(self.transform, cols, rows)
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
        out = _bilinear_many(self.heights_m, np.ravel(row).astype(np.float64),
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
            from scipy.ndimage import maximum_filter

            rows, cols = self.shape
            nbr, nbc = -(-rows // 8), -(-cols // 8)
            padded = np.full((nbr * 8, nbc * 8), -np.inf, dtype=np.float32)
            padded[:rows, :cols] = np.where(np.isfinite(self.heights_m), self.heights_m, -np.inf)
            blocks = padded.reshape(nbr, 8, nbc, 8).max(axis=(1, 3))
            cached = maximum_filter(blocks, size=3, mode="constant", cval=-np.inf)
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
        (:func:`seacam.terrain.dsm_surface.refine_dsm`), or at its own cell centres when
        twice as finely would exceed ``MAX_REFINED_CELLS``. Cached on the object, so
        ``heights_m`` must not be changed in place afterwards."""
        if self.surface == "bilinear":
            return self
        cached = self.__dict__.get("_drawn")
        if cached is None:
            from seacam.terrain.dsm_surface import MAX_REFINED_CELLS, refine_dsm

            rows, cols = self.shape
            cached = refine_dsm(self, 2 if 4 * rows * cols <= MAX_REFINED_CELLS else 1)
            object.__setattr__(self, "_drawn", cached)
        return cached

    def with_surface(self, surface: str) -> "Dsm":
        """The same grid with another ``surface`` (what its values are)."""
        return Dsm(self.heights_m, self.transform, self.crs, self.source, surface=surface)


def _corner(transform: affine.Affine, col: float, row: float) -> tuple[float, float]:
    """(x, y) of a (col, row) position in cell-edge coordinates of a north-up transform."""
    return transform.c + col * transform.a + row * transform.b, transform.f + col * transform.d + row * transform.e


@njit(cache=True)
def _bilinear_many(grid, row, col):
    out = np.empty(row.shape[0], dtype=np.float64)
    rows, cols = grid.shape
    for i in range(row.shape[0]):
        r, c = row[i], col[i]
        if not (r >= 0.0 and c >= 0.0 and r <= rows - 1 and c <= cols - 1):
            out[i] = np.nan
            continue
        r0 = min(int(r), rows - 2)
        c0 = min(int(c), cols - 2)
        fr, fc = r - r0, c - c0
        top = grid[r0, c0] * (1.0 - fc) + grid[r0, c0 + 1] * fc
        bottom = grid[r0 + 1, c0] * (1.0 - fc) + grid[r0 + 1, c0 + 1] * fc
        out[i] = top * (1.0 - fr) + bottom * fr
    return out


# ---------------------------------------------------------------------- reading
def read_dsm(path: str | os.PathLike, target_crs=None, surface: str | None = None) -> Dsm:
    """Read a DSM: a GeoTIFF in any CRS (nodata -> NaN) or an SRTM ``.hgt`` tile.

    Geographic grids are reprojected to the local UTM zone of their centre (or to
    ``target_crs``), bilinear, with square cells of the finer native spacing.
    ``surface`` (:class:`Dsm`): what the values are; None or "auto": the file's
    ``AREA_OR_POINT`` (and seacam's own tag), "point" for ``.hgt`` tiles.

    Raises
    ------
    BadInputError
        The file is missing or unreadable, or has no CRS.
    """
    path = Path(path)
    if surface == "auto":
        surface = None
    if surface is not None and surface not in SURFACES:
        raise BadInputError("dsm surface", f"must be auto or one of {', '.join(SURFACES)}, got {surface!r}")
    override = surface
    if not path.is_file():
        raise BadInputError("dsm", f"no such file: {str(path)!r}")
    if path.suffix.lower() == ".hgt":
        heights, transform, crs = _read_hgt(path)
        surface = "point"  # SRTM heights are posted on the grid lines
    else:
        try:
            with rasterio.open(path) as src:
                if src.crs is None:
                    raise BadInputError("crs", "missing: the DSM has no coordinate reference system "
                                        "(georeference it, e.g. gdal_edit.py -a_srs EPSG:25833)", str(path))
                band = src.read(1, masked=True)
                heights = np.ma.filled(band.astype(np.float32), np.nan)
                transform, crs = src.transform, pyproj.CRS.from_user_input(src.crs.to_wkt())
                tags = src.tags()
                surface = "point" if str(tags.get("AREA_OR_POINT", "Area")).lower() == "point" else "area"
                # seacam's own tag only adds what AREA_OR_POINT cannot say ("bilinear" is
                # written as Point), so an AREA_OR_POINT edited later still counts
                if surface == "point" and tags.get(_SURFACE_TAG) == "bilinear":
                    surface = "bilinear"
        except rasterio.errors.RasterioIOError as error:
            raise BadInputError("dsm", f"cannot read {str(path)!r}: {error}") from None
    surface = override or surface
    if target_crs is None and not crs.is_projected:
        left, top = _corner(transform, 0, 0)
        right, bottom = _corner(transform, heights.shape[1], heights.shape[0])
        target_crs = utm_crs_for((top + bottom) / 2.0, (left + right) / 2.0)
    if target_crs is not None and pyproj.CRS.from_user_input(target_crs) != crs:
        return reproject_dsm(heights, transform, crs, target_crs, source=str(path), surface=surface)
    return Dsm(heights, transform, crs, str(path), surface=surface)


def _read_hgt(path: Path):
    """SRTM tile: square big-endian int16, samples on the grid lines, row 0 north."""
    match = _HGT_NAME.match(path.stem)
    if not match:
        raise BadInputError("dsm", f"an .hgt file is named like N69E018.hgt, got {path.name!r}")
    lat0 = int(match.group(2)) * (1 if match.group(1).upper() == "N" else -1)
    lon0 = int(match.group(4)) * (1 if match.group(3).upper() == "E" else -1)
    raw = np.fromfile(path, dtype=">i2")
    n = int(round(math.sqrt(raw.size)))
    if n * n != raw.size or n < 2:
        raise BadInputError("dsm", f"not a square int16 grid ({raw.size} samples)", str(path))
    heights = raw.reshape(n, n).astype(np.float32)
    heights[raw.reshape(n, n) == -32768] = np.nan  # SRTM voids
    step = 1.0 / (n - 1)
    # Samples sit on the grid lines: sample (0, 0) is the NW corner, so cell edges are
    # half a step outside the tile.
    transform = affine.Affine(step, 0.0, lon0 - step / 2, 0.0, -step, lat0 + 1 + step / 2)
    return heights, transform, pyproj.CRS.from_epsg(4326)


def reproject_dsm(heights, transform, crs, target_crs, source: str = "<memory>",
                  cell_m: float | None = None, surface: str = "area") -> Dsm:
    """Reproject a height grid to ``target_crs`` (on its drawn surface; NaN outside / nodata).

    ``cell_m``: the square output cell; default the finer of the two native spacings
    measured on the ground at the grid's centre. ``surface``: the source's (:class:`Dsm`).
    Sources of cell means or point heights are resampled on their cubic spline
    (:class:`seacam.terrain.dsm_surface.SplineSampler`: the surface seacam draws for them)
    and give point heights; a "bilinear" source is resampled bilinear and stays so.
    """
    crs = pyproj.CRS.from_user_input(crs)
    target = pyproj.CRS.from_user_input(target_crs)
    rows, cols = heights.shape
    if cell_m is None:
        cx, cy = _corner(transform, cols / 2, rows / 2)
        to_target = pyproj.Transformer.from_crs(crs, target, always_xy=True)
        x0, y0 = to_target.transform(cx, cy)
        xa, ya = to_target.transform(cx + transform.a, cy)
        xb, yb = to_target.transform(cx, cy + transform.e)
        cell_m = min(math.hypot(xa - x0, ya - y0), math.hypot(xb - x0, yb - y0))
    # output grid: the source's outline (densified) in the target CRS, snapped to cell_m
    edge = np.linspace(0.0, 1.0, 101)
    outline_c = np.concatenate([edge * cols, np.full(101, cols), edge * cols, np.zeros(101)])
    outline_r = np.concatenate([np.zeros(101), edge * rows, np.full(101, rows), edge * rows])
    ox, oy = _corner(transform, outline_c, outline_r)
    tx, ty = pyproj.Transformer.from_crs(crs, target, always_xy=True).transform(ox, oy)
    x_min = math.floor(np.min(tx) / cell_m) * cell_m
    y_max = math.ceil(np.max(ty) / cell_m) * cell_m
    width = int(math.ceil((np.max(tx) - x_min) / cell_m))
    height = int(math.ceil((y_max - np.min(ty)) / cell_m))
    dst_transform = affine.Affine(cell_m, 0.0, x_min, 0.0, -cell_m, y_max)
    # The source's drawn surface at each output cell centre (exactly; GDAL's warper widens
    # its kernel where the grids are rotated against each other, which smooths the terrain).
    cols_out = dst_transform.c + (np.arange(width) + 0.5) * dst_transform.a
    rows_out = dst_transform.f + (np.arange(height) + 0.5) * dst_transform.e
    to_source = pyproj.Transformer.from_crs(target, crs, always_xy=True)
    out = np.empty((height, width), dtype=np.float32)
    src = np.ascontiguousarray(heights, dtype=np.float32)
    sample = None
    if surface in ("area", "point"):
        # resample the terrain the values stand for (their cubic spline), not the bilinear
        # facets between them: the output holds its heights at the new centres
        from seacam.terrain.dsm_surface import SplineSampler

        sample = SplineSampler(src, surface, source)
    for start in range(0, height, 512):  # in bands: bounded memory for large grids
        ys = rows_out[start:start + 512]
        xx, yy = np.meshgrid(cols_out, ys)
        sx, sy = to_source.transform(xx.ravel(), yy.ravel())
        col = (np.asarray(sx) - transform.c) / transform.a - 0.5
        row = (np.asarray(sy) - transform.f) / transform.e - 0.5
        values = _bilinear_many(src, row, col) if sample is None else sample(row, col)
        out[start:start + len(ys)] = values.reshape(len(ys), width)
    return Dsm(out, dst_transform, target, source, surface="bilinear" if surface == "bilinear" else "point")


def write_dsm(dsm: Dsm, path: str | os.PathLike, force: bool = False) -> Path:
    """Write a DSM as a tiled, compressed float32 GeoTIFF (nodata NaN), atomically."""
    path = Path(path)
    if path.exists() and not force:
        raise BadInputError("out", f"{str(path)!r} exists (use --force to overwrite)")
    rows, cols = dsm.shape
    fd, tmp = tempfile.mkstemp(suffix=".tif", dir=path.parent or ".")
    os.close(fd)
    try:
        with rasterio.open(tmp, "w", driver="GTiff", width=cols, height=rows, count=1, dtype="float32",
                           crs=dsm.crs.to_wkt(), transform=dsm.transform, nodata=np.nan,
                           compress="deflate", predictor=3, tiled=cols >= 256 and rows >= 256) as dst:
            dst.write(dsm.heights_m, 1)
            dst.update_tags(**{"AREA_OR_POINT": "Area" if dsm.surface == "area" else "Point",
                               _SURFACE_TAG: dsm.surface})
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def downsample(dsm: Dsm, factor: int, method: str = "mean") -> Dsm:
    """A coarser DSM, ``factor`` x ``factor`` cells per new cell.

    method:
      "mean": block means (NaN if a block has none); cells left over at the right/bottom
          edges are dropped. Lowers sharp summits (a skyline sinks a little).
      "decimate": every ``factor``-th cell, the new cells centred on kept original cell
          centres, so the surface passes through the original heights there.
      "max": block maxima (an upper bound of the surface; a skyline rises a little).
    """
    factor = int(factor)
    if factor < 1:
        raise BadInputError("factor", f"must be a positive integer, got {factor!r}")
    if method not in ("mean", "decimate", "max"):
        raise BadInputError("method", f"must be 'mean', 'decimate' or 'max', got {method!r}")
    if factor == 1:
        return dsm
    t = dsm.transform
    if method == "decimate":
        offset = (factor - 1) // 2
        heights = np.ascontiguousarray(dsm.heights_m[offset::factor, offset::factor])
        # new cell centres = old centres of (offset + factor * i)
        x0 = t.c + (offset + 0.5) * t.a - 0.5 * factor * t.a
        y0 = t.f + (offset + 0.5) * t.e - 0.5 * factor * t.e
        transform = affine.Affine(t.a * factor, 0.0, x0, 0.0, t.e * factor, y0)
        # kept cells are samples at the new centres, whatever the source's cells were
        return Dsm(heights, transform, dsm.crs, f"{dsm.source} (every {factor})",
                   surface="bilinear" if dsm.surface == "bilinear" else "point")
    rows, cols = dsm.shape[0] // factor, dsm.shape[1] // factor
    blocks = dsm.heights_m[: rows * factor, : cols * factor].reshape(rows, factor, cols, factor)
    valid = np.isfinite(blocks)
    if method == "max":
        with np.errstate(invalid="ignore"):
            heights = np.where(valid.any(axis=(1, 3)), np.where(valid, blocks, -np.inf).max(axis=(1, 3)),
                               np.nan).astype(np.float32)
    else:
        total = np.where(valid, blocks, 0.0).sum(axis=(1, 3), dtype=np.float64)
        count = valid.sum(axis=(1, 3))
        with np.errstate(invalid="ignore", divide="ignore"):
            heights = np.where(count > 0, total / count, np.nan).astype(np.float32)
    transform = affine.Affine(t.a * factor, 0.0, t.c, 0.0, t.e * factor, t.f)
    # a block mean is an area mean whatever the source was; a block maximum is meant as an
    # upper bound drawn as it is
    return Dsm(heights, transform, dsm.crs, f"{dsm.source} (1/{factor} {method})",
               surface="area" if method == "mean" else "bilinear")
