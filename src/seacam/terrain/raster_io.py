"""Raster files: GeoTIFFs through rasterio and SRTM ``.hgt`` tiles, read and checked, DSMs written.

The only code of seacam that opens raster files. :func:`read_raster` reads band 1 of a
GeoTIFF with its georeference and refuses what would be read wrong or not at all (a
header claiming more than ``MAX_RASTER_CELLS`` cells, a non-finite, degenerate or rotated
transform, a grid with no data); :func:`read_dsm` turns a GeoTIFF or ``.hgt`` tile into a
:class:`~seacam.terrain.dsm.Dsm` in metres, :func:`write_dsm` writes one. The POC maps of
:mod:`seacam.search` are read with :func:`read_raster` too.

Units: a DSM's cells and heights are metres. A grid whose CRS is geographic, or projected
in another linear unit (US survey feet), is reprojected to the local UTM zone; its heights
are converted from the unit the file states (the band's unit type, e.g. ``us-ft``, else
the vertical axis of a compound CRS) and refused when a non-metric file states none.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import affine
import numpy as np
import pyproj
import rasterio
import rasterio.errors

from seacam.errors import BadInputError
from seacam.geometry import crs_to_geodetic, utm_crs_for
from seacam.io.atomic import atomic_write_bytes, check_writable
from seacam.terrain.dsm import MAX_REFINED_CELLS, Dsm, edge_xy
from seacam.terrain.dsm_surface import SURFACES
from seacam.terrain.resample import reproject_dsm

__all__ = ["Raster", "read_raster", "read_dsm", "write_dsm", "MAX_RASTER_CELLS"]

#: The most cells a raster may have: as many as seacam can draw a DSM with at all.
MAX_RASTER_CELLS = MAX_REFINED_CELLS
#: No surface lies farther from the sea (Everest 8849 m, Challenger Deep -10935 m): larger
#: heights are an undeclared nodata value or another unit.
MAX_ABS_HEIGHT_M = 12_000.0
#: Projected coordinates of places on Earth stay well within this many metres.
_MAX_PROJECTED_M = 1e8
_SURFACE_TAG = "SEACAM_SURFACE"
_HGT_NAME = re.compile(r"^([NS])(\d{2})([EW])(\d{3})$", re.IGNORECASE)
_US_FOOT_M = 1200.0 / 3937.0
# a band's unit type as GDAL tools write it -> metres
_HEIGHT_UNITS_M = {
    "m": 1.0, "metre": 1.0, "meter": 1.0, "metres": 1.0, "meters": 1.0,
    "ft": 0.3048, "foot": 0.3048, "feet": 0.3048, "international foot": 0.3048,
    "us-ft": _US_FOOT_M, "ftus": _US_FOOT_M, "us_ft": _US_FOOT_M, "foot_us": _US_FOOT_M,
    "us survey foot": _US_FOOT_M, "us_survey_foot": _US_FOOT_M,
}


@dataclass(frozen=True)
class Raster:
    """Band 1 of a GeoTIFF and its georeference, as :func:`read_raster` checked them.

    Attributes
    ----------
    values : (rows, cols) numpy.ma.MaskedArray
        The band in its stored type, masked where it is nodata.
    transform : affine.Affine
        North-up grid (col, row) of cell edges -> (x, y) in ``crs`` units; finite.
    crs : pyproj.CRS or None
        None when the file has none.
    tags : dict
        The file's metadata tags (``AREA_OR_POINT`` etc.).
    units : str
        Band 1's unit type ("" when the file states none).
    source : str
        The file.
    """

    values: np.ma.MaskedArray
    transform: affine.Affine
    crs: pyproj.CRS | None
    tags: dict
    units: str
    source: str

    @property
    def horizontal_crs(self) -> pyproj.CRS | None:
        """The CRS without its vertical part (itself unless it is compound)."""
        if self.crs is not None and self.crs.is_compound:
            return self.crs.sub_crs_list[0]
        return self.crs

    @property
    def metres_per_unit(self) -> float | None:
        """Metres per unit of the CRS's x and y (0.3048006 for US survey feet); None for a
        geographic CRS or none."""
        crs = self.horizontal_crs
        if crs is None or not crs.is_projected:
            return None
        return float(crs.axis_info[0].unit_conversion_factor)

    def centre_lat_lon_deg(self) -> tuple[float, float]:
        """WGS84 (lat, lon) of the grid's centre, degrees."""
        rows, cols = self.values.shape
        x, y = edge_xy(self.transform, cols / 2.0, rows / 2.0)
        lat, lon = crs_to_geodetic(x, y, self.horizontal_crs)
        return float(lat), float(lon)


def read_raster(path: str | os.PathLike, field: str, max_cells: int = MAX_RASTER_CELLS) -> Raster:
    """Read band 1 of a GeoTIFF, checked.

    Parameters
    ----------
    path : path of the file.
    field : str
        The user's name of the file (a flag or file field, e.g. ``"dsm"``, ``"poc_map"``),
        named in errors.
    max_cells : int
        The most cells the grid may have; checked on the header, before reading.

    Raises
    ------
    BadInputError
        The file is missing or unreadable, claims more than ``max_cells`` cells, has no
        geotransform or a non-finite, zero-sized, rotated or off-Earth one, or no data at all.
    """
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise BadInputError(field, f"no such file: {where!r}")
    try:
        with warnings.catch_warnings():
            # a file without a georeference is refused below, with the reason, not warned about
            warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
            src = rasterio.open(path)
        with src:
            rows, cols = src.height, src.width
            if not rows * cols <= max_cells:
                raise BadInputError(field, f"its header claims {cols:,} x {rows:,} cells (at most {max_cells:,}): "
                                    "crop it to the area needed", where)
            transform = src.transform
            if transform.is_identity and not src.gcps[0]:
                raise BadInputError(field, "has no geotransform: it is not georeferenced (e.g. gdal_edit.py "
                                    "-a_ullr ULX ULY LRX LRY -a_srs EPSG:25833)", where)
            crs = None if src.crs is None else pyproj.CRS.from_user_input(src.crs.to_wkt())
            _check_transform(transform, crs, rows, cols, field, where)
            values = src.read(1, masked=True)
            tags = src.tags()
            units = (src.units[0] or "") if src.units else ""
    except rasterio.errors.RasterioError as error:
        reason = error.__cause__ or error  # GDAL's own message, where rasterio points to it
        raise BadInputError(field, f"cannot read {where!r}: {reason}") from None
    valid = ~np.ma.getmaskarray(values)
    if values.dtype.kind == "f":
        valid &= np.isfinite(values.data)
    if not valid.any():
        raise BadInputError(field, "has no data: every cell is nodata", where)
    return Raster(values, transform, crs, tags, str(units).strip(), where)


def _check_transform(transform: affine.Affine, crs, rows: int, cols: int, field: str, where: str) -> None:
    """Refuse a grid transform seacam would misread: non-finite, zero cells, rotated, off Earth."""
    coefficients = tuple(transform)[:6]
    if not all(math.isfinite(v) for v in coefficients):
        raise BadInputError(field, f"its geotransform is not finite: {coefficients}", where)
    if transform.b != 0 or transform.d != 0:
        raise BadInputError(field, f"must be north-up (no rotation), got the geotransform {coefficients}", where)
    if transform.a == 0 or transform.e == 0:
        raise BadInputError(field, f"its cells have zero size: geotransform {coefficients}", where)
    xs, ys = edge_xy(transform, np.array([0.0, cols]), np.array([0.0, rows]))
    if crs is None:
        return
    horizontal = crs.sub_crs_list[0] if crs.is_compound else crs
    if horizontal.is_projected:
        limit = _MAX_PROJECTED_M / horizontal.axis_info[0].unit_conversion_factor
        off_earth = not (np.all(np.abs(xs) <= limit) and np.all(np.abs(ys) <= limit))
    else:  # degrees; a tile's cell edges may lie half a cell beyond a pole
        off_earth = not (np.all(np.abs(xs) <= 540.0) and np.all(np.abs(ys) <= 90.0 + abs(transform.e)))
    if off_earth:
        raise BadInputError(field, f"its grid lies beyond any place on Earth: x {xs[0]:.6g} .. {xs[1]:.6g}, "
                            f"y {ys[0]:.6g} .. {ys[1]:.6g} in {horizontal.to_string()}", where)


# ---------------------------------------------------------------------- DSMs
def read_dsm(path: str | os.PathLike, target_crs=None, surface: str | None = None) -> Dsm:
    """Read a DSM: a GeoTIFF in any CRS (nodata -> NaN) or an SRTM ``.hgt`` tile.

    Grids in a geographic CRS or one not in metres are reprojected to the local UTM zone
    of their centre (or to ``target_crs``) with square cells of the finer native spacing
    (:func:`seacam.terrain.resample.reproject_dsm`); heights in feet are converted to
    metres (module docstring). ``surface`` (:class:`Dsm`): what the values are; None or
    "auto": the file's ``AREA_OR_POINT`` (and seacam's own tag), "point" for ``.hgt`` tiles.

    Raises
    ------
    BadInputError
        The file is missing or unreadable, has no CRS, heights in no stated unit under a
        non-metric CRS, heights beyond +-12 km, or what :func:`read_raster` refuses.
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
        raster = None
        metric = False
    else:
        raster = read_raster(path, "dsm")
        if raster.crs is None:
            raise BadInputError("crs", "missing: the DSM has no coordinate reference system "
                                "(georeference it, e.g. gdal_edit.py -a_srs EPSG:25833)", str(path))
        heights = np.ma.filled(raster.values.astype(np.float32), np.nan)
        heights[~np.isfinite(heights)] = np.nan  # +-inf: no data either
        metres = _metres_per_height_unit(raster)
        if metres != 1.0:
            heights = (heights.astype(np.float64) * metres).astype(np.float32)
        transform, crs = raster.transform, raster.crs
        surface = "point" if str(raster.tags.get("AREA_OR_POINT", "Area")).lower() == "point" else "area"
        # seacam's own tag only adds what AREA_OR_POINT cannot say ("bilinear" is written as
        # Point), so an AREA_OR_POINT edited later still counts
        if surface == "point" and raster.tags.get(_SURFACE_TAG) == "bilinear":
            surface = "bilinear"
        metric = raster.metres_per_unit == 1.0
        if not metric:
            crs = raster.horizontal_crs  # reprojected: the heights are converted already
    highest = float(np.nanmax(np.abs(heights)))
    if highest > MAX_ABS_HEIGHT_M:
        raise BadInputError("dsm", f"has heights of {highest:.6g} m, beyond any surface on Earth: an undeclared "
                            "nodata value (declare it, e.g. gdal_edit.py -a_nodata VALUE) or another unit",
                            str(path))
    surface = override or surface
    if target_crs is None and not metric:
        if raster is not None and raster.metres_per_unit is not None:  # projected, in feet
            target_crs = utm_crs_for(*raster.centre_lat_lon_deg())
        else:  # geographic: x is the longitude, y the latitude
            left, top = edge_xy(transform, 0, 0)
            right, bottom = edge_xy(transform, heights.shape[1], heights.shape[0])
            target_crs = utm_crs_for((top + bottom) / 2.0, (left + right) / 2.0)
    if target_crs is not None and pyproj.CRS.from_user_input(target_crs) != crs:
        return reproject_dsm(heights, transform, crs, target_crs, source=str(path), surface=surface)
    return Dsm(heights, transform, crs, str(path), surface=surface)


def _metres_per_height_unit(raster: Raster) -> float:
    """Metres per unit of a DSM's values: the band's unit type, else the vertical axis of a
    compound CRS, else metres when the CRS is metric or geographic; refused otherwise."""
    if raster.units:
        metres = _HEIGHT_UNITS_M.get(raster.units.lower())
        if metres is None:
            raise BadInputError("dsm", f"heights in an unknown unit {raster.units!r} (metres or feet expected)",
                                raster.source)
        return metres
    if raster.crs.is_compound and len(raster.crs.sub_crs_list) > 1:
        return float(raster.crs.sub_crs_list[1].axis_info[0].unit_conversion_factor)
    per_unit = raster.metres_per_unit
    if per_unit is None or per_unit == 1.0:
        return 1.0
    unit = raster.horizontal_crs.axis_info[0].unit_name
    raise BadInputError("dsm", f"its CRS is in {unit} and the file does not say in what unit its heights are "
                        "(no band unit type, no vertical CRS): set the band's unit type (e.g. gdal_edit.py "
                        "-units us-ft) or reproject it to metres", raster.source)


def _read_hgt(path: Path):
    """SRTM tile: square big-endian int16, samples on the grid lines, row 0 north."""
    match = _HGT_NAME.match(path.stem)
    if not match:
        raise BadInputError("dsm", f"an .hgt file is named like N69E018.hgt, got {path.name!r}")
    lat0 = int(match.group(2)) * (1 if match.group(1).upper() == "N" else -1)
    lon0 = int(match.group(4)) * (1 if match.group(3).upper() == "E" else -1)
    samples = path.stat().st_size // 2
    n = int(round(math.sqrt(samples)))
    if n * n * 2 != path.stat().st_size or n < 2:
        raise BadInputError("dsm", f"not a square int16 grid ({path.stat().st_size} bytes)", str(path))
    if n * n > MAX_RASTER_CELLS:
        raise BadInputError("dsm", f"{n:,} x {n:,} samples (at most {MAX_RASTER_CELLS:,})", str(path))
    raw = np.fromfile(path, dtype=">i2")
    heights = raw.reshape(n, n).astype(np.float32)
    heights[raw.reshape(n, n) == -32768] = np.nan  # SRTM voids
    if np.isnan(heights).all():
        raise BadInputError("dsm", "has no data: every sample is a void (-32768)", str(path))
    step = 1.0 / (n - 1)
    # Samples sit on the grid lines: sample (0, 0) is the NW corner, so cell edges are
    # half a step outside the tile.
    transform = affine.Affine(step, 0.0, lon0 - step / 2, 0.0, -step, lat0 + 1 + step / 2)
    return heights, transform, pyproj.CRS.from_epsg(4326)


def write_dsm(dsm: Dsm, path: str | os.PathLike, force: bool = False) -> Path:
    """Write a DSM as a tiled, compressed float32 GeoTIFF (nodata NaN, heights in metres),
    atomically (:mod:`seacam.io.atomic`); an existing file only with ``force``."""
    path = check_writable(Path(path), force)
    rows, cols = dsm.shape
    with rasterio.MemoryFile() as memory:
        with memory.open(driver="GTiff", width=cols, height=rows, count=1, dtype="float32",
                         crs=dsm.crs.to_wkt(), transform=dsm.transform, nodata=np.nan,
                         compress="deflate", predictor=3, tiled=cols >= 256 and rows >= 256) as dst:
            dst.write(dsm.heights_m, 1)
            dst.units = ("metre",)
            dst.update_tags(**{"AREA_OR_POINT": "Area" if dsm.surface == "area" else "Point",
                               _SURFACE_TAG: dsm.surface})
        atomic_write_bytes(path, memory.read())
    return path
