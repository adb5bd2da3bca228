"""The ray march over a DSM's drawn surface: along one profile, every sample that rises above
all nearer ones (thesis 3.2.1), compiled (numba).

A profile is a polyline of nodes on the grid (fractional row/col indices and the ground
distance from the camera's foot at each, :func:`seacam.terrain.skyline_elements.profile_nodes`).
:func:`march_profile` walks it outward from half a cell beyond the camera and keeps the
running maximum of tan(elevation) on the (effective) sphere,

    tan(elevation) = ((h - a) - (R + h)(1 - cos g)) / ((R + h) sin g),   g = d / R,

recording each sample that raises it: the last is the skyline element of the profile, and
each one is terrain that a voxel-space renderer shows in the band of elevations it
reveals (:mod:`seacam.sim.skyline`). Both use this one march, so the photos' skyline is
the skyline elements' to the last bit.

Sampling (``mode``): ``EXACT`` finds the maxima of the bilinear surface exactly (along a
line it is quadratic inside each cell: its maximum lies where the line crosses a row or
column of cell centres, or at the vertex of a concave piece); ``BILINEAR`` and
``NEAREST`` sample every ``step`` cells (for comparison; nearest-cell is the thesis's
Bresenham walk). Empty space is skipped with the DSM's dilated block maxima
(:meth:`seacam.terrain.dsm.Dsm.block_max_m`), and the march stops where no height of the
grid could rise any more.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["EXACT", "BILINEAR", "NEAREST", "REACHED_END", "HIDDEN_BEYOND", "MAX_DISTANCE", "RISE_FIELDS",
           "march_profile", "new_rises"]

EXACT, BILINEAR, NEAREST = 0, 1, 2  # sampling modes
# how a march ended: it left the grid or its last node; nothing farther could rise above the
# running maximum; it passed the drawing distance
REACHED_END, HIDDEN_BEYOND, MAX_DISTANCE = 0, 1, 2
#: The columns of the rises :func:`march_profile` records, one row per rise: tan(elevation),
#: ground distance (m), height (m), fractional row and column of the sample, and the cell
#: (row, col of its lower corner) whose bilinear surface gave the height.
RISE_FIELDS = ("tan_elevation", "distance_m", "height_m", "row", "col", "cell_row", "cell_col")
_N_FIELDS = len(RISE_FIELDS)
SKIP_CELLS = 7.0  # empty-space skip length; block_max covers 7 cells plus a neighbour
_CHECK_EVERY = 32  # samples between the checks whether anything farther could still rise


@njit(cache=True)
def new_rises(capacity=256):
    """An empty (capacity, len(RISE_FIELDS)) float64 buffer for :func:`march_profile`."""
    return np.empty((capacity, _N_FIELDS), dtype=np.float64)


@njit(cache=True, inline="always")
def _one_minus_cos_and_sin(g):
    if g < 0.05:
        g2 = g * g
        c1 = g2 * (0.5 - g2 * (1.0 / 24.0 - g2 * (1.0 / 720.0)))
        s = g * (1.0 - g2 * (1.0 / 6.0 - g2 * (1.0 / 120.0)))
        return c1, s
    return 1.0 - math.cos(g), math.sin(g)


@njit(cache=True, inline="always")
def _sample(grid, r, c, nearest):
    rows, cols = grid.shape
    if nearest:
        return grid[int(r + 0.5), int(c + 0.5)]
    r0 = min(int(r), rows - 2)
    c0 = min(int(c), cols - 2)
    fr = r - r0
    fc = c - c0
    top = grid[r0, c0] + (grid[r0, c0 + 1] - grid[r0, c0]) * fc
    bottom = grid[r0 + 1, c0] + (grid[r0 + 1, c0 + 1] - grid[r0 + 1, c0]) * fc
    return top + (bottom - top) * fr


@njit(cache=True, inline="always")
def _advance(grid, r_a, c_a, ur, uc, t, seg, step, mode):
    """One step along a straight piece of profile from index-space distance ``t``.

    Returns (t_new, t1, h1, t2, h2): where to continue and up to two samples (NaN t1 when
    there is none); t_new < 0 when the profile has left the grid.

    EXACT: the bilinear surface along a line is quadratic inside each cell, so its maximum
    lies where the line crosses a row or column of cell centres, or at the vertex of a
    concave piece: both are returned (the vertex's elevation differs from the piece's
    true maximum elevation only to second order in its ~1 % change of distance).
    BILINEAR / NEAREST: one sample at ``t``, then ``step`` further.
    """
    rows, cols = grid.shape
    if mode != EXACT:
        r = r_a + ur * t
        c = c_a + uc * t
        if not (r >= 0.0 and c >= 0.0 and r <= rows - 1 and c <= cols - 1):
            return -1.0, np.nan, np.nan, t, np.nan
        return t + step, np.nan, np.nan, t, _sample(grid, r, c, mode == NEAREST)
    probe = t + 1e-7
    rm = r_a + ur * probe
    cm = c_a + uc * probe
    if not (rm >= 0.0 and cm >= 0.0 and rm < rows - 1 and cm < cols - 1):
        return -1.0, np.nan, np.nan, t, np.nan
    r0 = int(rm)
    c0 = int(cm)
    t_end = seg
    if ur > 0.0:
        t_end = min(t_end, (r0 + 1 - r_a) / ur)
    elif ur < 0.0:
        t_end = min(t_end, (r0 - r_a) / ur)
    if uc > 0.0:
        t_end = min(t_end, (c0 + 1 - c_a) / uc)
    elif uc < 0.0:
        t_end = min(t_end, (c0 - c_a) / uc)
    if t_end <= t:
        t_end = t + 1e-6
    h00 = grid[r0, c0]
    ar = grid[r0 + 1, c0] - h00
    ac = grid[r0, c0 + 1] - h00
    q = grid[r0 + 1, c0 + 1] - h00 - ar - ac
    fr0 = r_a - r0
    fc0 = c_a - c0
    fr = fr0 + ur * t_end
    fc = fc0 + uc * t_end
    h_end = h00 + ar * fr + ac * fc + q * fr * fc
    t_v = np.nan
    h_v = np.nan
    curvature = q * ur * uc
    if curvature < 0.0:
        vertex = -(ar * ur + ac * uc + q * (ur * fc0 + uc * fr0)) / (2.0 * curvature)
        if t < vertex < t_end:
            fr = fr0 + ur * vertex
            fc = fc0 + uc * vertex
            t_v = vertex
            h_v = h00 + ar * fr + ac * fc + q * fr * fc
    return t_end, t_v, h_v, t_end, h_end


@njit(cache=True, inline="always")
def _can_skip(block_max, r, c, d_near, d_far, alt, radius, best):
    """True if no height within SKIP_CELLS of (r, c) can beat tan(elevation) ``best``.

    Heights are bounded by the dilated block maximum hb; tan(elevation) of a point of
    height h at distance d is at most (h - alt) / ((R + h) sin(d / R)) (the curvature drop
    only lowers it), which for hb >= alt is largest at the near end, else at the far end.
    """
    rows = block_max.shape[0] * 8
    cols = block_max.shape[1] * 8
    if not (r >= 0.0 and c >= 0.0 and r < rows and c < cols):
        return False
    hb = block_max[int(r) >> 3, int(c) >> 3]
    d_ref = d_near if hb >= alt else d_far
    s_ref = _one_minus_cos_and_sin(d_ref / radius)[1]
    return s_ref > 0.0 and (hb - alt) / ((radius + hb) * s_ref) <= best


@njit(cache=True)
def march_profile(grid, block_max, node_row, node_col, node_dist, step, alt, radius, h_max, max_dist, mode,
                  rises):
    """March one profile outward over ``grid``, recording every sample that rises above all
    nearer ones.

    Parameters
    ----------
    grid : (rows, cols) float32
        The drawn surface's heights (``Dsm.drawn().heights_m``), metres; NaN: no data.
    block_max : float32
        Its ``Dsm.block_max_m()``.
    node_row, node_col, node_dist : (m,) float64
        The profile's nodes: fractional grid indices and ground distance (m).
    step : float
        Sample spacing of BILINEAR and NEAREST, cells (EXACT ignores it).
    alt, radius, h_max : float
        Camera height above the sea, (effective) earth radius and the grid's highest
        height, metres.
    max_dist : float
        Drawing distance, metres (inf: none).
    mode : EXACT | BILINEAR | NEAREST
    rises : (capacity, 7) float64
        A buffer (:func:`new_rises`); a larger one is returned when it fills.

    Returns
    -------
    n : int
        Rises recorded, in ``rises[:n]`` (columns ``RISE_FIELDS``), nearest first, their
        tan(elevation) increasing; ``rises[n - 1]`` is the profile's skyline element.
    ended : REACHED_END | HIDDEN_BEYOND | MAX_DISTANCE
    rises : the buffer (the one given unless it had to grow)
    """
    n, ended = _march(grid, block_max, node_row, node_col, node_dist, step, alt, radius, h_max, max_dist,
                      mode, rises)
    if n > rises.shape[0]:  # rare: march again into a buffer that holds them all (same rises)
        rises = new_rises(max(n, 2 * rises.shape[0]))
        n, ended = _march(grid, block_max, node_row, node_col, node_dist, step, alt, radius, h_max, max_dist,
                          mode, rises)
    return n, ended, rises


@njit(cache=True)
def _march(grid, block_max, node_row, node_col, node_dist, step, alt, radius, h_max, max_dist, mode, rises):
    """:func:`march_profile` into ``rises`` as far as it holds them; returns (n, ended), n
    counting all rises, also those it had no room for. (Growing the buffer inside the loop
    made the march 1.6 x slower.)"""
    m = node_row.shape[0]
    capacity = rises.shape[0]
    rh = radius + h_max
    skip = SKIP_CELLS if mode == EXACT else max(1, int(SKIP_CELLS / step)) * step
    # beyond the central angle g0 the best conceivable element (height h_max) only sinks
    g0 = math.acos(rh / (radius + alt)) if alt > h_max else 0.0
    best = -np.inf
    n = 0
    ended = REACHED_END
    done = False
    counter = 0
    t_start = 0.5  # half a cell out: not the camera's own cell
    for j in range(m - 1):
        r_a, c_a, d_a = node_row[j], node_col[j], node_dist[j]
        dr = node_row[j + 1] - r_a
        dc = node_col[j + 1] - c_a
        dd = node_dist[j + 1] - d_a
        seg = math.sqrt(dr * dr + dc * dc)
        if seg <= 0.0:
            continue
        ur, uc, ud = dr / seg, dc / seg, dd / seg
        t = t_start
        t_check = t
        while t < seg:
            if t >= t_check:
                if _can_skip(block_max, r_a + ur * t, c_a + uc * t, d_a + ud * t,
                             d_a + ud * (t + skip), alt, radius, best):
                    t += skip
                    t_check = t
                    continue
                t_check = t + skip
            t_new, t1, h1, t2, h2 = _advance(grid, r_a, c_a, ur, uc, t, seg, step, mode)
            if t_new < 0.0:
                done = True
                break
            for which in range(2):
                ts = t1 if which == 0 else t2
                h = h1 if which == 0 else h2
                if ts != ts or h != h:  # no sample, or nodata
                    continue
                d = d_a + ud * ts
                if d > max_dist:
                    done = True
                    ended = MAX_DISTANCE
                    break
                g = d / radius
                c1, s = _one_minus_cos_and_sin(g)
                ratio = ((h - alt) - (radius + h) * c1) / ((radius + h) * s)
                if ratio > best:
                    best = ratio
                    if n < capacity:
                        rises[n, 0] = ratio
                        rises[n, 1] = d
                        rises[n, 2] = h
                        rises[n, 3] = r_a + ur * ts
                        rises[n, 4] = c_a + uc * ts
                        probe = t + 1e-7  # as _advance picks the cell
                        rises[n, 5] = int(r_a + ur * probe)
                        rises[n, 6] = int(c_a + uc * probe)
                    n += 1
                counter += 1
                if counter >= _CHECK_EVERY:
                    counter = 0
                    if g > g0 and ((h_max - alt) - rh * c1) / (rh * s) < best:
                        done = True
                        ended = HIDDEN_BEYOND
                        break
            if done:
                break
            t = t_new
        if done:
            break
        t_start = t - seg  # carry the step across the node
    return n, ended
