"""IAMSAR patterns: geometry of the waypoints."""

import math

import numpy as np
import shapely
import pytest

from seacam.errors import BadInputError
from seacam.search.patterns import expanding_square, parallel_track, sector_search, split_pattern

ATOL_M = 1e-9


def test_expanding_square_track_spacing_is_the_sweep_width():
    spacing = 400.0
    points = expanding_square(spacing, 4800.0)
    legs = np.diff(points, axis=0)
    lengths = np.linalg.norm(legs, axis=1)
    expected = np.repeat(np.arange(1, len(lengths) // 2 + 1), 2) * spacing
    np.testing.assert_allclose(lengths, expected, atol=ATOL_M)
    assert lengths.max() <= 4800.0
    np.testing.assert_allclose(points[0], [0.0, 0.0])
    # successive parallel legs in the same direction are one spacing further out
    for k in range(len(legs) - 4):
        a, b = points[k], points[k + 4]
        if np.allclose(legs[k] / lengths[k], legs[k + 4] / lengths[k + 4]):
            across = np.array([-legs[k][1], legs[k][0]]) / lengths[k]
            assert abs((b - a) @ across) == pytest.approx(spacing, abs=ATOL_M)
    # right turns of 90 deg: cross product of successive legs is positive (N then E)
    cross = legs[:-1, 0] * legs[1:, 1] - legs[:-1, 1] * legs[1:, 0]
    assert np.all(cross > 0)


def test_sector_search_passes_the_datum_with_legs_of_the_radius():
    radius = 1500.0
    points = sector_search(radius, datum_ne=(100.0, -50.0))
    offsets = points - np.array([100.0, -50.0])
    distances = np.linalg.norm(offsets, axis=1)
    assert np.all(np.isclose(distances, 0.0) | np.isclose(distances, radius))
    assert np.sum(np.isclose(distances, 0.0)) == 1 + 3 * 2  # start and three per pass
    legs = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert np.all(np.isclose(legs, radius))  # outward, cross and inward legs all = R
    # second pass is rotated by 30 deg
    first_out = math.atan2(offsets[1, 1], offsets[1, 0])
    second_out = math.atan2(offsets[10, 1], offsets[10, 0])
    assert math.degrees(second_out - first_out) == pytest.approx(30.0)


def test_parallel_track_lanes_cover_the_rectangle():
    points = parallel_track(400.0, (-2400.0, -2400.0), (4800.0, 4800.0), start_corner="se")
    east = points[0::2, 1]
    assert points[0, 0] == -2400.0 and points[0, 1] == pytest.approx(2200.0)
    np.testing.assert_allclose(np.diff(east), -400.0)
    assert len(east) == 12
    np.testing.assert_allclose(points[1::2, 1], east)


def test_bad_pattern_input():
    with pytest.raises(BadInputError, match="spacing_m"):
        expanding_square(0.0, 1000.0)
    with pytest.raises(BadInputError, match="start_corner"):
        parallel_track(100.0, (0, 0), (1000, 1000), start_corner="x")


def test_patterns_beyond_the_waypoint_bound_are_refused_before_they_are_built():
    from seacam.errors import BadInputError
    from seacam.search.patterns import MAX_WAYPOINTS, expanding_square, parallel_track

    with pytest.raises(BadInputError, match="waypoints"):
        expanding_square(1e-3, 4800.0)
    with pytest.raises(BadInputError, match="waypoints"):
        parallel_track(1e-3, (0.0, 0.0), (4800.0, 4800.0))
    # just inside the bound it is built, and has what the count promised
    assert len(parallel_track(4800.0 / (MAX_WAYPOINTS // 2), (0.0, 0.0), (100.0, 4800.0))) <= MAX_WAYPOINTS


@pytest.mark.parametrize("count", [2, 3])
def test_offset_expanding_squares_together_leave_no_gap(count):
    """Square rings S apart leave a point at most S/2 from a track along the sides and
    (2 - sqrt 2) S on the diagonals (between the corners of rings h and h + S, the point
    x past the inner corner is sqrt(2) x from it and S - x from the outer ring). The
    aircraft together keep that bound; one square of spacing N S alone does not."""
    spacing, side = 300.0, 6000.0
    routes = split_pattern("expanding-square", count, spacing, side)
    assert len(routes) == count
    grid = np.arange(-side / 2 + spacing, side / 2 - spacing + 1e-9, spacing / 8)
    samples = shapely.points(np.array(np.meshgrid(grid, grid)).reshape(2, -1).T)
    reach = shapely.distance(shapely.MultiLineString([shapely.LineString(r) for r in routes]), samples)
    bound = (2.0 - math.sqrt(2.0)) * spacing
    assert reach.max() <= bound + 1e-6
    if count > 1:
        alone = shapely.distance(shapely.LineString(expanding_square(count * spacing, side)), samples)
        assert alone.max() > 1.5 * bound


def test_parallel_sub_areas_tile_the_square_with_lanes_s_apart():
    spacing, side, count = 400.0, 4800.0, 3
    routes = split_pattern("parallel", count, spacing, side)
    lanes = np.sort(np.concatenate([np.unique(r[:, 1]) for r in routes]))
    # lanes S/2 inside each sub-area's edges: with 1600 m strips, S = 400 m, all S apart
    np.testing.assert_allclose(lanes, -side / 2 + spacing / 2 + spacing * np.arange(side / spacing), atol=1e-9)
    for k, route in enumerate(routes):
        assert route[:, 1].min() > -side / 2 + k * side / count
        assert route[:, 1].max() < -side / 2 + (k + 1) * side / count
        assert route[:, 0].min() == -side / 2 and route[:, 0].max() == side / 2


def test_split_sectors_are_turned():
    one, two = split_pattern("sector", 2, 100.0, 2000.0)
    np.testing.assert_allclose(np.vstack([one, two[1:]]), sector_search(1000.0), atol=1e-9)


def test_the_follower_plan_stays_on_the_leg_and_keeps_its_leg_index():
    """A plan of 20 one-second steps from a point on a long northward leg, heading
    along it, stays within 5 m of the leg line (the L1 law holds it there); asking for
    the plan leaves the follower's leg index where it was."""
    from seacam.search.mission import WaypointFollower
    from seacam.search.vehicle import Wind, step_nb

    wind = Wind(9.9, math.radians(45.0))
    follower = WaypointFollower(np.array([[3000.0, 0.0], [3000.0, 3000.0]]), (0.0, 0.0), 22.0,
                                wind, math.radians(45.0))
    controls = follower.controls(np.array([100.0, 0.0, 0.0]), 20, 1.0)
    assert follower.target == 0
    n, e, c = 100.0, 0.0, 0.0
    for u_v, u_phi in controls:
        n, e, c, _ = step_nb(n, e, c, u_v, u_phi, wind.speed_mps, wind.to_rad, 1.0)
        assert abs(e) < 5.0
    assert n > 100.0 + 20 * 20.0  # it flew on along the leg at ~26 m/s over ground
    assert np.all(controls[:, 0] == 22.0)
