"""DSMs resampled: coarser (:func:`downsample`) or into another CRS (:func:`reproject_dsm`).

Both resample the terrain the values stand for: block statistics of the cells, or the
drawn surface (:mod:`seacam.terrain.dsm_surface`) at the new cell centres. Finer grids of
the same surface are :func:`seacam.terrain.dsm.refine_dsm`.
"""

from __future__ import annotations

import math

import affine
import numpy as np
import pyproj

from seacam.errors import BadInputError
from seacam.terrain.dsm import MAX_REFINED_CELLS, Dsm, edge_xy
from seacam.terrain.dsm_surface import SplineSampler, bilinear_at

__all__ = ["downsample", "reproject_dsm"]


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


def reproject_dsm(heights, transform, crs, target_crs, source: str = "<memory>",
                  cell_m: float | None = None, surface: str = "area",
                  max_cells: int = MAX_REFINED_CELLS) -> Dsm:
    """Reproject a height grid to ``target_crs`` (on its drawn surface; NaN outside / nodata).

    ``cell_m``: the square output cell; default the finer of the two native spacings
    measured on the ground at the grid's centre. ``surface``: the source's (:class:`Dsm`).
    Sources of cell means or point heights are resampled on their cubic spline
    (:class:`seacam.terrain.dsm_surface.SplineSampler`: the surface seacam draws for them)
    and give point heights; a "bilinear" source is resampled bilinear and stays so.

    Raises
    ------
    BadInputError
        The output grid would exceed ``max_cells`` cells.
    """
    crs = pyproj.CRS.from_user_input(crs)
    target = pyproj.CRS.from_user_input(target_crs)
    rows, cols = heights.shape
    if cell_m is None:
        cx, cy = edge_xy(transform, cols / 2, rows / 2)
        to_target = pyproj.Transformer.from_crs(crs, target, always_xy=True)
        x0, y0 = to_target.transform(cx, cy)
        xa, ya = to_target.transform(cx + transform.a, cy)
        xb, yb = to_target.transform(cx, cy + transform.e)
        cell_m = min(math.hypot(xa - x0, ya - y0), math.hypot(xb - x0, yb - y0))
    # output grid: the source's outline (densified) in the target CRS, snapped to cell_m
    edge = np.linspace(0.0, 1.0, 101)
    outline_c = np.concatenate([edge * cols, np.full(101, cols), edge * cols, np.zeros(101)])
    outline_r = np.concatenate([np.zeros(101), edge * rows, np.full(101, rows), edge * rows])
    ox, oy = edge_xy(transform, outline_c, outline_r)
    tx, ty = pyproj.Transformer.from_crs(crs, target, always_xy=True).transform(ox, oy)
    x_min = math.floor(np.min(tx) / cell_m) * cell_m
    y_max = math.ceil(np.max(ty) / cell_m) * cell_m
    width = int(math.ceil((np.max(tx) - x_min) / cell_m))
    height = int(math.ceil((y_max - np.min(ty)) / cell_m))
    if not width * height <= max_cells:  # also catches non-finite sizes
        raise BadInputError("dsm", f"reprojected to {target.to_string()} with {cell_m:.3g} m cells it would be "
                            f"{width:,} x {height:,} cells (at most {max_cells:,}): crop it to the area in view",
                            source)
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
        sample = SplineSampler(src, surface, source)
    for start in range(0, height, 512):  # in bands: bounded memory for large grids
        ys = rows_out[start:start + 512]
        xx, yy = np.meshgrid(cols_out, ys)
        sx, sy = to_source.transform(xx.ravel(), yy.ravel())
        col = (np.asarray(sx) - transform.c) / transform.a - 0.5
        row = (np.asarray(sy) - transform.f) / transform.e - 0.5
        values = bilinear_at(src, row, col) if sample is None else sample(row, col)
        out[start:start + len(ys)] = values.reshape(len(ys), width)
    return Dsm(out, dst_transform, target, source, surface="bilinear" if surface == "bilinear" else "point")
