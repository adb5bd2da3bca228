"""Per-pixel kernels (numba) both sea renderers share: the ray of a pixel from the coarse
ray grid, the sea point it hits, and the wave slopes there with level of detail."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: LLVM's fast-math flags the pixel kernels may use: reassociation, reciprocals, contraction,
#: approximate functions, no signed zeros; never "nnan"/"ninf" (a NaN horizon row means "no
#: horizon in this column", and fast-math would drop the isnan test).
SAFE_FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}

__all__ = ["SAFE_FASTMATH", "pixel_ray", "sea_cover", "mirror", "bilinear_wrap", "sea_hit", "wave_sample", "fresnel_water", "fresnel_lut", "lut_reflectance", "wave_tiles"]


def wave_tiles(waves, time_s: float):
    """The wave field's tiles at a time as kernel inputs: (C, 5, n, n) float32 tiles,
    (C, 3) cell sizes and the cosine and sine of each tile's turn, (C,) slope variances."""
    waves.at(time_s)
    # channels 3, 4: the coarse tile's long-wave slopes (zeros in the finer tiles)
    zeros = np.zeros_like(waves._tiles[0][0])
    tiles = np.stack([np.stack(list(t) + [zeros] * (5 - len(t))) for t in waves._tiles]).astype(np.float32)
    cells = np.array([[c.cell_m, math.cos(c.rotation_rad), math.sin(c.rotation_rad)] for c in waves.cascades])
    variances = np.array([float(np.var(t[1]) + np.var(t[2])) for t in waves._tiles], np.float64)
    return tiles, cells, variances


@njit(cache=True, inline="always")
def pixel_ray(rays, step, u, v):
    """Unit ray (3 floats) of pixel (u, v), bilinear in the coarse grid (every ``step`` px)."""
    gx, gy = u / step, v / step
    j, i = int(gx), int(gy)
    if j >= rays.shape[1] - 1:
        j = rays.shape[1] - 2
    if i >= rays.shape[0] - 1:
        i = rays.shape[0] - 2
    fx, fy = gx - j, gy - i
    w00, w01, w10, w11 = (1 - fy) * (1 - fx), (1 - fy) * fx, fy * (1 - fx), fy * fx
    x = w00 * rays[i, j, 0] + w01 * rays[i, j + 1, 0] + w10 * rays[i + 1, j, 0] + w11 * rays[i + 1, j + 1, 0]
    y = w00 * rays[i, j, 1] + w01 * rays[i, j + 1, 1] + w10 * rays[i + 1, j, 1] + w11 * rays[i + 1, j + 1, 1]
    z = w00 * rays[i, j, 2] + w01 * rays[i, j + 1, 2] + w10 * rays[i + 1, j, 2] + w11 * rays[i + 1, j + 1, 2]
    norm = math.sqrt(x * x + y * y + z * z)
    return x / norm, y / norm, z / norm


@njit(cache=True, inline="always")
def sea_cover(horizon_v, sky_up, all_sea, u, v):
    """Fraction of pixel (u, v) below the horizon (the row of its column, NaN: none there)."""
    hv = horizon_v[u]
    if math.isnan(hv):
        return 1.0 if all_sea else 0.0
    if sky_up:
        return min(max(v + 0.5 - hv, 0.0), 1.0)
    return min(max(hv - v + 0.5, 0.0), 1.0)


@njit(cache=True, inline="always")
def mirror(dn, de, dd, slope_n, slope_e):
    """A ray's incidence cosine on a facet of these slopes and its mirror direction."""
    nn, ne, nd = -slope_n, -slope_e, -1.0  # the facet's upward normal, NED
    norm = math.sqrt(nn * nn + ne * ne + nd * nd)
    nn, ne, nd = nn / norm, ne / norm, nd / norm
    cos_i = -(dn * nn + de * ne + dd * nd)
    if cos_i < 0.02:
        cos_i = 0.02
    return cos_i, dn + 2 * cos_i * nn, de + 2 * cos_i * ne, dd + 2 * cos_i * nd, nn, ne, nd


@njit(cache=True, inline="always")
def bilinear_wrap(tile, x, y):
    """A periodic (n, n) tile at column x, row y (in cells), bilinear."""
    i0, i1, j0, j1, fx, fy = _corners(tile.shape[0], x, y)
    return ((1 - fy) * ((1 - fx) * tile[i0, j0] + fx * tile[i0, j1])
            + fy * ((1 - fx) * tile[i1, j0] + fx * tile[i1, j1]))


@njit(cache=True, inline="always")
def sea_hit(rd, altitude, max_distance):
    """Distance along a ray (down component ``rd``) to the flat sea below, capped at the
    horizon's distance; the sea point's shading needs only this (geometry's sphere places
    the horizon and the objects)."""
    d = rd if rd > 1e-5 else 1e-5
    t = altitude / d
    return t if t < max_distance else max_distance


@njit(cache=True, inline="always")
def _corners(n, x, y):
    """Periodic bilinear corners and weights on an n x n tile (x along columns)."""
    x0, y0 = math.floor(x), math.floor(y)
    fx, fy = x - x0, y - y0
    j0 = int(x0 - n * math.floor(x0 / n))
    i0 = int(y0 - n * math.floor(y0 / n))
    j1 = j0 + 1 if j0 + 1 < n else 0
    i1 = i0 + 1 if i0 + 1 < n else 0
    return i0, i1, j0, j1, fx, fy


@njit(cache=True, inline="always")
def _lerp(tiles, c, k, i0, i1, j0, j1, fx, fy):
    return ((1 - fy) * ((1 - fx) * tiles[c, k, i0, j0] + fx * tiles[c, k, i0, j1])
            + fy * ((1 - fx) * tiles[c, k, i1, j0] + fx * tiles[c, k, i1, j1]))


@njit(cache=True, inline="always")
def wave_sample(tiles, cells, variances, north, east, footprint_m):
    """(height of the coarse tile, slope_n, slope_e, resolved slope variance, and the
    slope_n, slope_e of the long waves alone) at a point.

    A tile fades out as the pixel's footprint grows from one to two of its cells (its
    shortest waves are then below the pixel, would alias, and belong to the unresolved
    slope statistics instead).
    """
    height = 0.0
    sn = 0.0
    se = 0.0
    resolved = 0.0
    sn0 = 0.0
    se0 = 0.0
    n = tiles.shape[2]
    for c in range(tiles.shape[0]):
        cell, cs, sn_ = cells[c, 0], cells[c, 1], cells[c, 2]
        w = 2.0 - footprint_m / cell
        if w <= 0.0:
            continue
        if w > 1.0:
            w = 1.0
        x, y = cs * north + sn_ * east, -sn_ * north + cs * east  # the tile's axes
        i0, i1, j0, j1, fx, fy = _corners(n, y / cell, x / cell)
        if c == 0:
            height = _lerp(tiles, c, 0, i0, i1, j0, j1, fx, fy)
        gx = _lerp(tiles, c, 1, i0, i1, j0, j1, fx, fy)
        gy = _lerp(tiles, c, 2, i0, i1, j0, j1, fx, fy)
        sn += w * (cs * gx - sn_ * gy)
        se += w * (sn_ * gx + cs * gy)
        if c == 0:
            lx = _lerp(tiles, c, 3, i0, i1, j0, j1, fx, fy)
            ly = _lerp(tiles, c, 4, i0, i1, j0, j1, fx, fy)
            sn0, se0 = cs * lx - sn_ * ly, sn_ * lx + cs * ly
        resolved += w * variances[c]
    return height, sn, se, resolved, sn0, se0


def fresnel_water(cos_i, n_real, n_imag=0.0):
    """Unpolarised Fresnel reflectance of water (complex index n + ik) at incidence cos_i."""
    cos_i = np.asarray(cos_i, np.complex128)
    n = complex(n_real, n_imag)
    cos_t = np.sqrt(1.0 - (1.0 - cos_i * cos_i) / (n * n))
    rs = (cos_i - n * cos_t) / (cos_i + n * cos_t)
    rp = (n * cos_i - cos_t) / (n * cos_i + cos_t)
    return 0.5 * (np.abs(rs) ** 2 + np.abs(rp) ** 2)


FRESNEL_LUT_SIZE = 1025


def fresnel_lut(n_real: float, n_imag: float = 0.0) -> np.ndarray:
    """Reflectance at cos_i = 0, 1/1024, ..., 1 (for :func:`lut_reflectance`)."""
    return fresnel_water(np.linspace(0.0, 1.0, FRESNEL_LUT_SIZE), n_real, n_imag).astype(np.float64)


@njit(cache=True, inline="always")
def lut_reflectance(lut, cos_i):
    x = cos_i * (lut.shape[0] - 1)
    if x <= 0.0:
        return lut[0]
    i = int(x)
    if i >= lut.shape[0] - 1:
        return lut[-1]
    f = x - i
    return lut[i] * (1.0 - f) + lut[i + 1] * f
