"""The longer lookahead (PlannerConfig.lookahead_s): the swarm's best plan against the
pattern's continuation, each followed by the pattern, over the longer horizon."""

import math

import numpy as np
import pytest

from seacam.search.area import SearchGrid
from seacam.search.cost import CostContext, CostWeights
from seacam.search.mission import PlannerConfig, WaypointFollower, _longer_lookahead
from seacam.search.pso import solve
from seacam.search.vehicle import Wind

CALM = Wind(0.0, 0.0)
PLANNER = PlannerConfig()  # K = 20 steps of 1 s, lookahead 120 s
STATE0 = np.array([0.0, -1800.0, math.pi / 2])  # heading east along north = 0


def _case(corridor_end_east_m, blob_reward):
    """40 x 40 cells of 100 m around the datum, no wind: a corridor of unit rewards along
    north = 0 (the two rows a track there covers) from the UAV to ``corridor_end_east_m``,
    the pattern's leg; and a blob of 3 x 3 cells of ``blob_reward`` each, 300-600 m north
    of the UAV, reached only by leaving the corridor. The PSO (seeded) plans over 20 s."""
    rewards = np.zeros((40, 40))
    centres_e = -2000.0 + 100.0 * (np.arange(40) + 0.5)
    corridor = (centres_e > -1800.0) & (centres_e < corridor_end_east_m)
    rewards[19:21, corridor] = 1.0
    rewards[23:26, 2:5] = blob_reward  # north 300..600 m, east -1800..-1500 m
    grid = SearchGrid(rewards, 100.0, (-2000.0, -2000.0))
    follower = WaypointFollower(np.array([[0.0, 2000.0]]), STATE0, 22.0, CALM, math.radians(45.0))
    context = CostContext(grid, np.zeros(grid.shape, bool), STATE0, [22.0, 0.0], np.zeros((0, 20, 2)),
                          PLANNER.steps, PLANNER.ts_s, CALM, PLANNER.sensor_radius_m,
                          PLANNER.separation_m, CostWeights(), 22.0)
    pattern = follower.controls(STATE0, 120, 1.0)
    result = solve(context, PLANNER.bounds, PLANNER.pso, np.random.default_rng(3),
                   seeds=pattern[None, :20])
    return grid, context, follower, pattern, result


def _choose(grid, context, follower, pattern, result):
    visited0 = np.zeros(grid.rewards.size, np.uint8)
    controls, took_pattern = _longer_lookahead(context, result, pattern, follower, grid, visited0, STATE0,
                                               np.array([22.0, 0.0]), 120, PLANNER, CALM)
    assert not took_pattern or np.array_equal(controls, pattern[:20])  # the flag names the pattern's plan
    return controls


LONG_LEG = (2000.0, 1.5)  # a 3.8 km leg, a faint blob
SHORT_LEG = (-1400.0, 10.0)  # a 400 m leg, a heavy blob


@pytest.mark.parametrize("case", [LONG_LEG, SHORT_LEG])
def test_the_twenty_second_plan_leaves_the_leg(case):
    grid, context, _, pattern, result = _case(*case)
    # the premise of the next two tests: over K = 20 s the swarm's plan beats the leg
    assert result.cost < context.evaluate(pattern[None, :20].reshape(1, -1))[0]
    assert not np.array_equal(result.controls, pattern[:20])


def test_a_long_leg_is_kept_over_a_detour_it_would_lose_later():
    """The corridor runs 3.8 km and the blob holds 9 x 1.5: the 20 s plan bends towards
    the blob (the potential Phi pulls it there), which over 120 s delays the 2 x 26 cells
    the leg collects by the way back to it, for little; the plan flown is the leg."""
    grid, context, follower, pattern, result = _case(*LONG_LEG)
    chosen = _choose(grid, context, follower, pattern, result)
    np.testing.assert_array_equal(chosen, pattern[:20])


def test_a_leg_that_ends_soon_gives_way_to_the_blob():
    """The corridor ends 400 m on (2 x 4 cells) and the blob holds 9 x 10: over 120 s
    the blob gives more than the leg's end and the empty ground beyond it, and the
    swarm's plan is flown."""
    grid, context, follower, pattern, result = _case(*SHORT_LEG)
    chosen = _choose(grid, context, follower, pattern, result)
    np.testing.assert_array_equal(chosen, result.controls)


@pytest.mark.parametrize("bad", [-1.0, math.inf, math.nan])
def test_a_lookahead_that_is_not_a_duration_is_refused(bad):
    from seacam.errors import BadInputError

    with pytest.raises(BadInputError, match="lookahead_s"):
        PlannerConfig(lookahead_s=bad)
