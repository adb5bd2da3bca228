"""The ray march shared by the skyline elements and the renderer, against closed forms and a
dense walk along the profile."""

from __future__ import annotations

import math

import affine
import numpy as np
import pytest

from seacam.terrain import Dsm, generate_dsm
from seacam.terrain.ray_march import (
    BILINEAR,
    EXACT,
    HIDDEN_BEYOND,
    MAX_DISTANCE,
    REACHED_END,
    march_profile,
    new_rises,
)

RADIUS_M = 6_371_000.0
ALT_M = 40.0


@pytest.fixture(scope="module")
def coast():
    dsm = generate_dsm(400, 10.0, seed=7, max_height_m=600.0, sea_radius_m=800.0)
    return dsm, dsm.heights_m.astype(np.float64)


def _line(start, azimuth_rad, length_cells, cell_m=10.0):
    """Two nodes of a straight profile on the grid (rows southwards), distances in metres."""
    r0, c0 = start
    dr, dc = -math.cos(azimuth_rad), math.sin(azimuth_rad)
    rows = np.array([r0, r0 + dr * length_cells])
    cols = np.array([c0, c0 + dc * length_cells])
    return rows, cols, np.array([0.0, length_cells * cell_m])


def _tan_elevation(distance_m, height_m, alt_m=ALT_M, radius_m=RADIUS_M):
    g = np.asarray(distance_m) / radius_m
    one_minus_cos = 2.0 * np.sin(0.5 * g) ** 2  # without the cancellation of 1 - cos(g)
    return ((height_m - alt_m) - (radius_m + height_m) * one_minus_cos) / ((radius_m + height_m) * np.sin(g))


def _bilinear(grid, row, col):
    r0 = np.minimum(np.floor(row).astype(int), grid.shape[0] - 2)
    c0 = np.minimum(np.floor(col).astype(int), grid.shape[1] - 2)
    fr, fc = row - r0, col - c0
    return (grid[r0, c0] * (1 - fr) * (1 - fc) + grid[r0, c0 + 1] * (1 - fr) * fc
            + grid[r0 + 1, c0] * fr * (1 - fc) + grid[r0 + 1, c0 + 1] * fr * fc)


def _march(dsm, nodes, mode=EXACT, max_dist=np.inf, block_max=None, rises=None, alt=ALT_M):
    grid = dsm.heights_m
    n, ended, found = march_profile(grid, dsm.block_max_m() if block_max is None else block_max, *nodes,
                                    0.5, alt, RADIUS_M, dsm.max_height_m(), max_dist, mode,
                                    new_rises() if rises is None else rises)
    return found[:n].copy(), ended


@pytest.mark.parametrize("azimuth_deg", [0.0, 37.0, 90.0, 151.0, 222.0, 300.0])
def test_rises_are_the_running_maxima_of_the_bilinear_surface(coast, azimuth_deg):
    dsm, grid = coast
    nodes = _line((199.5, 200.2), math.radians(azimuth_deg), 195.0)
    rises, ended = _march(dsm, nodes)
    assert len(rises) >= 2 and ended in (REACHED_END, HIDDEN_BEYOND)
    tan, dist, height, row, col = rises[:, :5].T
    assert np.all(np.diff(tan) > 0) and np.all(np.diff(dist) > 0)
    # each rise: a point of the bilinear surface, its elevation the closed form on the sphere
    np.testing.assert_allclose(height, _bilinear(grid, row, col), atol=1e-9)
    np.testing.assert_allclose(tan, _tan_elevation(dist, height), rtol=1e-12, atol=1e-15)
    # its height came from the cell it names
    assert np.all((row - rises[:, 5] >= -1e-6) & (row - rises[:, 5] <= 1 + 1e-6))
    assert np.all((col - rises[:, 6] >= -1e-6) & (col - rises[:, 6] <= 1 + 1e-6))
    # the last rise is the profile's maximum: a walk of 1/2000-cell steps finds none higher
    t = np.arange(0.5, 195.0, 5e-4)
    r, c = nodes[0][0] + (nodes[0][1] - nodes[0][0]) * t / 195.0, nodes[1][0] + (nodes[1][1] - nodes[1][0]) * t / 195.0
    inside = (r >= 0) & (c >= 0) & (r <= grid.shape[0] - 1) & (c <= grid.shape[1] - 1)
    dense = _tan_elevation(t[inside] * 10.0, _bilinear(grid, r[inside], c[inside]))
    assert tan[-1] >= dense.max() - 1e-12
    # ... and the walk misses a crest (a kink on a row or column of centres) by at most one
    # step's change of elevation there
    k = np.argmax(dense)
    slack = np.abs(np.diff(dense[max(k - 1, 0):k + 2])).max()
    assert tan[-1] <= dense.max() + slack


def test_skipping_empty_space_and_growing_the_buffer_change_nothing(coast):
    dsm, _ = coast
    nodes = _line((199.5, 200.2), math.radians(37.0), 195.0)
    rises, ended = _march(dsm, nodes)
    never_skip = np.full_like(dsm.block_max_m(), np.inf)
    unskipped, ended_unskipped = _march(dsm, nodes, block_max=never_skip)
    np.testing.assert_array_equal(rises, unskipped)
    grown, ended_grown = _march(dsm, nodes, rises=new_rises(1))
    np.testing.assert_array_equal(rises, grown)
    assert ended == ended_grown


def test_the_drawing_distance_ends_the_march(coast):
    dsm, _ = coast
    nodes = _line((199.5, 200.2), math.radians(151.0), 195.0)
    whole, _ = _march(dsm, nodes, mode=BILINEAR)
    cut, ended = _march(dsm, nodes, mode=BILINEAR, max_dist=900.0)
    assert ended == MAX_DISTANCE and cut[-1, 1] <= 900.0
    np.testing.assert_array_equal(cut, whole[whole[:, 1] <= 900.0])


def test_behind_a_wall_higher_than_all_else_the_march_stops():
    heights = np.zeros((300, 300), np.float32)
    heights[:, 150:152] = 100.0  # a wall 100 m high, its near face 45 m east of the camera
    dsm = Dsm(heights, affine.Affine(10.0, 0, 500_000.0, 0, -10.0, 7_700_000.0), "EPSG:32633",
              surface="bilinear")
    nodes = _line((150.0, 145.5), math.radians(90.0), 150.0)
    never_skip = np.full_like(dsm.block_max_m(), np.inf)  # sample every cell behind it
    rises, ended = _march(dsm, nodes, block_max=never_skip, alt=10.0)
    # beyond the wall no height of the grid (<= 100 m) can rise above its top, seen 45 m away
    assert ended == HIDDEN_BEYOND
    assert rises[-1, 2] == 100.0 and rises[-1, 1] == pytest.approx(45.0, abs=1e-9)
    assert rises[-1, 0] == pytest.approx(_tan_elevation(45.0, 100.0, alt_m=10.0), rel=1e-12)


def test_a_crest_inside_a_cell_is_found_at_its_vertex():
    # a saddle cell: 100 m on one diagonal, 0 on the other; along the 0-0 diagonal the bilinear
    # surface is 200 s (1 - s), a crest of 50 m at the cell's centre, where no row or column of
    # cell centres is crossed
    heights = np.zeros((120, 120), np.float32)
    heights[80, 81] = heights[81, 80] = 100.0
    dsm = Dsm(heights, affine.Affine(10.0, 0, 500_000.0, 0, -10.0, 7_700_000.0), "EPSG:32633",
              surface="bilinear")
    length = 35.0 * math.sqrt(2.0)
    nodes = (np.array([50.0, 85.0]), np.array([50.0, 85.0]), np.array([0.0, length * 10.0]))
    rises, _ = _march(dsm, nodes, block_max=np.full_like(dsm.block_max_m(), np.inf), alt=10.0)
    distance = 30.5 * math.sqrt(2.0) * 10.0
    assert rises[-1, 2] == pytest.approx(50.0, abs=1e-9)
    assert rises[-1, 1] == pytest.approx(distance, abs=1e-6)
    assert (rises[-1, 5], rises[-1, 6]) == (80.0, 80.0)
