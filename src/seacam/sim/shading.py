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

__all__ = ["SAFE_FASTMATH", "coarse_levels_needed", "max_footprint_m", "pixel_ray", "row_rays", "sea_cover", "mirror", "bilinear_wrap", "sea_hit", "wave_sample_row", "level_offset", "fresnel_water", "fresnel_lut", "lut_reflectance", "wave_tiles"]


def coarse_levels_needed(waves, max_footprint_m: float) -> int:
    """How many footprint levels of the coarse tile (level 0 the tile itself) a frame's
    kernel reads when no pixel's footprint exceeds ``max_footprint_m``: the level
    :func:`wave_sample_row` reaches and the next one it blends in (the footprint taken 1 %
    larger: a margin for rounding)."""
    top = waves.level_counts[0] - 1
    ratio = 1.01 * max_footprint_m / waves.cascades[0].cell_m
    if not math.isfinite(ratio):
        return top + 1
    level = 0
    while ratio > 2.0 and level < top:
        ratio *= 0.5
        level += 1
    return min(level + (1 if ratio > 1.0 else 0), top) + 1


def max_footprint_m(rays, altitude_m: float, max_distance_m: float, fpx: float) -> float:
    """An upper bound of the kernels' pixel footprint ``t / (f sin e)`` over a frame from
    its coarse ray grid (unit rays, (Hc, Wc, 3) NED): a pixel's ray is the normalised
    bilinear blend of four grid rays, so its down component is at least their smallest
    and the footprint, falling with it, at most theirs."""
    dd = float(np.min(rays[..., 2]))
    t = min(altitude_m / max(dd, 1e-5), max_distance_m)
    return t / (fpx * max(dd, 1e-4))


def level_offset(n: int, level: int) -> int:
    """First cell of footprint level ``level`` in :func:`wave_tiles`' flat pyramid of an
    (n, n) tile: the levels before it hold (n / 2^l)^2 cells each, 4 (n^2 - m^2) / 3 in
    all (m = n / 2^level)."""
    m = n >> level
    return 4 * (n * n - m * m) // 3


def wave_tiles(waves, time_s: float, max_footprint: float = math.inf, long_slopes: bool = True):
    """The wave field's tiles at a time as kernel inputs (the coarse tile's footprint
    levels only as far as a pixel footprint of ``max_footprint`` metres reads them,
    :func:`coarse_levels_needed`): (C, n, n, 2) float32 slopes of every tile (x, y on
    each tile's axes; the finer tiles are read from here), the coarse tile's footprint
    levels 0..L-1 as a flat float32 pyramid of 3 values a cell (slope x, slope y,
    height; level l is (n / 2^l)^2 cells from :func:`level_offset`, level 0 the tile
    itself) and one of 2 (its long waves' slopes x, y; empty without ``long_slopes``:
    then not computed, for a kernel that does not read them), (L,) the coarse tile's slope
    variance at each level, (C, 4) cell sizes, the cosine and sine of each tile's turn
    and the cells per metre, (C,) slope variances. The values of a cell lie side by side
    and a level's cells are contiguous: a pixel's bilinear fetch at any level reads four
    cells of one array, which stay in the cache from pixel to pixel along a row."""
    waves.at(time_s, coarse_levels_needed(waves, max_footprint), long_slopes)
    n = waves._tiles[0][0].shape[0]
    if n & (n - 1):
        raise ValueError(f"wave tiles must be a power of two a side, got {n}")
    slopes = np.empty((len(waves._tiles), n, n, 2), np.float32)
    for c, layers in enumerate(waves._tiles):
        slopes[c, :, :, 0], slopes[c, :, :, 1] = layers[1], layers[2]
    levels = waves._levels[0]
    cells_total = level_offset(n, len(levels))
    pyramid = np.empty(3 * cells_total, np.float32)
    long_pyramid = np.zeros(2 * cells_total if long_slopes else 0, np.float32)
    for level, layers in enumerate(levels):
        m, first = n >> level, level_offset(n, level)
        cell = pyramid[3 * first:3 * (first + m * m)].reshape(m, m, 3)
        cell[:, :, 0], cell[:, :, 1], cell[:, :, 2] = layers[1], layers[2], layers[0]
        if long_slopes:
            pair = long_pyramid[2 * first:2 * (first + m * m)].reshape(m, m, 2)
            pair[:, :, 0], pair[:, :, 1] = layers[3], layers[4]
    mip_variances = np.array([_slope_variance(t) for t in levels])
    cells = np.array([[c.cell_m, math.cos(c.rotation_rad), math.sin(c.rotation_rad), 1.0 / c.cell_m]
                      for c in waves.cascades])
    # the coarse tile is its own level 0: its variance once, not twice
    variances = np.array([mip_variances[0]] + [_slope_variance(t) for t in waves._tiles[1:]], np.float64)
    return slopes, pyramid, long_pyramid, mip_variances, cells, variances


def _slope_variance(layers) -> float:
    """The slope variance of a tile's (height, slope x, slope y, ...) fields, as float32 sums."""
    return float(np.var(layers[1]) + np.var(layers[2]))


@njit(cache=True)
def row_rays(rays, step, v, dn, de, dd):
    """The unit rays (into the (W,) arrays dn, de, dd) of the pixels of row ``v``: the two
    coarse-grid rows about it blended once for the row, then each pixel between two of
    those rays (the bilinear blend of :func:`pixel_ray`, in another order), normalised."""
    gy = v / step
    i = min(int(gy), rays.shape[0] - 2)
    fy = gy - i
    columns = rays.shape[1]
    blend = np.empty((columns, 3))
    for j in range(columns):
        for c in range(3):
            blend[j, c] = (1 - fy) * rays[i, j, c] + fy * rays[i + 1, j, c]
    for u in range(dn.shape[0]):
        gx = u / step
        j = min(int(gx), columns - 2)
        fx = gx - j
        x = (1 - fx) * blend[j, 0] + fx * blend[j + 1, 0]
        y = (1 - fx) * blend[j, 1] + fx * blend[j + 1, 1]
        z = (1 - fx) * blend[j, 2] + fx * blend[j + 1, 2]
        inv = 1.0 / math.sqrt(x * x + y * y + z * z)
        dn[u], de[u], dd[u] = x * inv, y * inv, z * inv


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
    """Periodic bilinear corners and weights on an n x n tile (x along columns); n is a
    power of two, so the wrap is a mask (two's complement: -1 & (n - 1) = n - 1)."""
    x0, y0 = math.floor(x), math.floor(y)
    fx, fy = x - x0, y - y0
    mask = n - 1
    j0, i0 = int(x0) & mask, int(y0) & mask
    return i0, (i0 + 1) & mask, j0, (j0 + 1) & mask, fx, fy


@njit(cache=True, inline="always")
def _lerp(tile, k, i0, i1, j0, j1, fx, fy):
    """Channel k of an (n, n, K) tile, bilinear between the corners."""
    return ((1 - fy) * ((1 - fx) * tile[i0, j0, k] + fx * tile[i0, j1, k])
            + fy * ((1 - fx) * tile[i1, j0, k] + fx * tile[i1, j1, k]))


@njit(cache=True, inline="always")
def _fetch(flat, k, a00, a01, a10, a11, fx, fy):
    """Value k of a flat pyramid at four cells' first values, bilinear (as :func:`_lerp`)."""
    return ((1 - fy) * ((1 - fx) * flat[a00 + k] + fx * flat[a01 + k])
            + fy * ((1 - fx) * flat[a10 + k] + fx * flat[a11 + k]))


@njit(cache=True, inline="always")
def _level_cells(n, level, x, y, inv_cell):
    """The four cells (flat indices of the pyramid's cells) and weights of footprint level
    ``level`` of an (n, n) coarse tile at (x, y) on its axes, metres."""
    m = n >> level
    first = 4 * (n * n - m * m) // 3
    scale = inv_cell / (1 << level)
    i0, i1, j0, j1, fx, fy = _corners(m, y * scale, x * scale)
    r0, r1 = first + i0 * m, first + i1 * m
    return r0 + j0, r0 + j1, r1 + j0, r1 + j1, fx, fy


@njit(cache=True, inline="always")
def _coarse_level(pyramid, long_slopes, n, level, x, y, inv_cell, with_long):
    """(slope x, slope y, height, long slope x, long slope y) of the coarse tile at
    (x, y) on its axes, metres, at footprint level ``level`` (0: the tile itself); the
    long slopes only ``with_long`` (else 0)."""
    c00, c01, c10, c11, fx, fy = _level_cells(n, level, x, y, inv_cell)
    a00, a01, a10, a11 = 3 * c00, 3 * c01, 3 * c10, 3 * c11
    gx = _fetch(pyramid, 0, a00, a01, a10, a11, fx, fy)
    gy = _fetch(pyramid, 1, a00, a01, a10, a11, fx, fy)
    h = _fetch(pyramid, 2, a00, a01, a10, a11, fx, fy)
    lx = ly = 0.0
    if with_long:
        b00, b01, b10, b11 = 2 * c00, 2 * c01, 2 * c10, 2 * c11
        lx = _fetch(long_slopes, 0, b00, b01, b10, b11, fx, fy)
        ly = _fetch(long_slopes, 1, b00, b01, b10, b11, fx, fy)
    return gx, gy, h, lx, ly


@njit(cache=True)
def _coarse_sample(pyramid, long_slopes, mip_variances, n, cs, sn_, inv_cell, north, east, footprint_m,
                   with_long):
    """The coarse tile's terms of :func:`wave_sample_row` at one point whose footprint
    exceeds a cell: (height, slope_n, slope_e, resolved variance, long slope_n, slope_e)."""
    ratio = footprint_m * inv_cell
    x, y = cs * north + sn_ * east, -sn_ * north + cs * east  # the tile's axes
    top = mip_variances.shape[0] - 1
    level = 0
    while ratio > 2.0 and level < top:
        ratio *= 0.5
        level += 1
    w, f = 1.0, 0.0  # the tile's weight, the next level's share
    if ratio > 1.0:
        if level < top:
            f = ratio - 1.0
        else:
            w = max(2.0 - ratio, 0.0)
    gx, gy, h, lx, ly = _coarse_level(pyramid, long_slopes, n, level, x, y, inv_cell, with_long)
    var = mip_variances[level]
    if f > 0.0:
        gx1, gy1, h1, lx1, ly1 = _coarse_level(pyramid, long_slopes, n, level + 1, x, y, inv_cell, with_long)
        gx, gy, h = gx + f * (gx1 - gx), gy + f * (gy1 - gy), h + f * (h1 - h)
        lx, ly = lx + f * (lx1 - lx), ly + f * (ly1 - ly)
        var += f * (mip_variances[level + 1] - var)
    return (w * h, w * (cs * gx - sn_ * gy), w * (sn_ * gx + cs * gy), w * var,
            w * (cs * lx - sn_ * ly), w * (sn_ * lx + cs * ly))


@njit(cache=True)
def wave_sample_row(slopes, pyramid, long_slopes, mip_variances, cells, variances, north, east, footprint_m,
                    height, sn, se, resolved, sn0, se0):
    """The waves a pixel of footprint ``footprint_m`` sees at each point of one image row
    ((W,) north, east, footprint, metres; tiles of :func:`wave_tiles`), into the (W,)
    arrays: the coarse tile's height, slope_n, slope_e, the resolved slope variance, and
    the slope_n, slope_e of the long waves alone (sn0, se0 of length 0: not wanted, not
    computed; likewise a ``height`` of length 0: the heights are not fetched). A pixel of
    negative footprint is skipped (its outputs are left as they are).

    The coarse tile (the long waves) is read at the footprint level whose cells match the
    footprint (2^l cells: the surface averaged over it), linearly between two levels, so
    a far pixel still sees the long waves it resolves; past its last level it fades out.
    A finer tile fades out as the footprint grows from one to two of its cells (its
    shortest waves are then below the pixel, would alias, and belong to the unresolved
    slope statistics instead).

    Tile by tile over the row, each loop short straight-line code: the coarse tile's near
    pixels (footprint within a cell: the tile itself), then its far ones (their levels),
    then each finer tile over the pixels it reaches; a finer tile no pixel of the row
    resolves is not read (LLVM vectorises none of them: the fetches are gathers)."""
    n = slopes.shape[1]
    width = north.shape[0]
    with_long = sn0.shape[0] > 0
    with_height = height.shape[0] > 0  # the thermal kernel reads slopes only
    cs, sn_, inv_cell = cells[0, 1], cells[0, 2], cells[0, 3]
    var = variances[0]
    far, smallest = 0, math.inf
    for u in range(width):
        fp = footprint_m[u]
        if fp >= 0.0:
            far += fp * inv_cell > 1.0
            smallest = min(smallest, fp)
    for u in range(width):
        fp = footprint_m[u]
        if fp < 0.0 or fp * inv_cell > 1.0:
            continue
        x, y = cs * north[u] + sn_ * east[u], -sn_ * north[u] + cs * east[u]
        i0, i1, j0, j1, fx, fy = _corners(n, y * inv_cell, x * inv_cell)
        r0, r1 = i0 * n, i1 * n
        c00, c01, c10, c11 = r0 + j0, r0 + j1, r1 + j0, r1 + j1
        a00, a01, a10, a11 = 3 * c00, 3 * c01, 3 * c10, 3 * c11
        gx = _fetch(pyramid, 0, a00, a01, a10, a11, fx, fy)
        gy = _fetch(pyramid, 1, a00, a01, a10, a11, fx, fy)
        if with_height:
            height[u] = _fetch(pyramid, 2, a00, a01, a10, a11, fx, fy)
        sn[u], se[u] = cs * gx - sn_ * gy, sn_ * gx + cs * gy
        resolved[u] = var
        if with_long:
            b00, b01, b10, b11 = 2 * c00, 2 * c01, 2 * c10, 2 * c11
            lx = _fetch(long_slopes, 0, b00, b01, b10, b11, fx, fy)
            ly = _fetch(long_slopes, 1, b00, b01, b10, b11, fx, fy)
            sn0[u], se0[u] = cs * lx - sn_ * ly, sn_ * lx + cs * ly
    for u in range(width if far else 0):
        fp = footprint_m[u]
        if fp * inv_cell > 1.0:
            h, a, b, r, a0, b0 = _coarse_sample(pyramid, long_slopes, mip_variances, n, cs, sn_, inv_cell,
                                                north[u], east[u], fp, with_long)
            sn[u], se[u], resolved[u] = a, b, r
            if with_height:
                height[u] = h
            if with_long:
                sn0[u], se0[u] = a0, b0
    for c in range(1, slopes.shape[0]):
        cs, sn_, inv_cell = cells[c, 1], cells[c, 2], cells[c, 3]
        if 2.0 - smallest * inv_cell <= 0.0:
            continue  # every pixel's footprint exceeds two of its cells: weight 0
        var = variances[c]
        tile = slopes[c]
        for u in range(width):
            fp = footprint_m[u]
            w = min(2.0 - fp * inv_cell, 1.0)
            if fp < 0.0 or w <= 0.0:
                continue
            x, y = cs * north[u] + sn_ * east[u], -sn_ * north[u] + cs * east[u]
            i0, i1, j0, j1, fx, fy = _corners(n, y * inv_cell, x * inv_cell)
            gx = _lerp(tile, 0, i0, i1, j0, j1, fx, fy)
            gy = _lerp(tile, 1, i0, i1, j0, j1, fx, fy)
            sn[u] += w * (cs * gx - sn_ * gy)
            se[u] += w * (sn_ * gx + cs * gy)
            resolved[u] += w * var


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
