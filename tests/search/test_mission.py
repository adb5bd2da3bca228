"""Cooperative missions: delay compensation, POS bookkeeping, separation in flight."""

import math

import numpy as np
import pytest

from seacam.search.area import poc_eq_a19
from seacam.search.experiment import Scenario, run_pattern, summarise
from seacam.search.mission import (MissionConfig, MissionResult, PlannerConfig, effective_sweep_width_m, pos_at_min,
                                   simulate_mission, start_states, time_to_pos_min)
from seacam.search.pso import PSOConfig

ATOL_M = 1e-6
SMALL = PlannerConfig(steps=10, pso=PSOConfig(particles=48, iterations=6))


@pytest.fixture(scope="module")
def mission():
    grid = poc_eq_a19((20, 20), 100.0)
    config = MissionConfig(n_uavs=3, minutes=1.5, record_plans_every=1)
    return grid, config, simulate_mission(grid, config, SMALL, np.random.default_rng(0))


def test_pos_is_the_reward_of_the_visited_cells(mission):
    grid, _, result = mission
    assert np.all(np.diff(result.pos) >= 0)
    assert result.pos[-1] == pytest.approx(grid.rewards[result.visited].sum(), rel=1e-12)
    assert 0 < result.pos[-1] <= 1
    # mission time starts at the first reward
    first = np.flatnonzero(result.pos > 0)[0]
    assert result.times_s[first] == pytest.approx(result.t_first_s)
    assert result.mission_min[-1] == pytest.approx(1.5, abs=1 / 60)


def test_plans_start_from_the_state_the_uav_reaches_after_the_delay(mission):
    _, config, result = mission
    dt = config.sim_dt_s
    for t0, uav, path in result.plans[:30]:
        index = int(round(t0 / dt))
        np.testing.assert_allclose(path[0], result.tracks[uav, index, :2], atol=ATOL_M)


def test_flown_tracks_keep_the_separation(mission):
    _, _, result = mission
    assert result.min_separation_m >= 100.0
    assert result.infeasible_plans == 0
    tracks = result.tracks[:, :, :2]
    gaps = [np.linalg.norm(tracks[i] - tracks[j], axis=1).min()
            for i in range(3) for j in range(i + 1, 3)]
    assert min(gaps) == pytest.approx(result.min_separation_m)


def test_same_seed_same_mission():
    grid = poc_eq_a19((16, 16), 100.0)
    config = MissionConfig(n_uavs=1, minutes=0.5)
    a = simulate_mission(grid, config, SMALL, np.random.default_rng(4))
    b = simulate_mission(grid, config, SMALL, np.random.default_rng(4))
    np.testing.assert_array_equal(a.tracks, b.tracks)


def test_starts_south_east_heading_for_the_datum():
    grid = poc_eq_a19()
    states = start_states(3, grid)
    assert np.all(states[:, 0] < grid.origin_ne[0]) and np.all(states[:, 1] > 2400.0)
    assert np.allclose(states[:, 2], math.radians(-45.0))
    assert np.linalg.norm(states[0, :2] - states[1, :2]) == pytest.approx(200.0)


def test_expanding_square_baseline_and_summary():
    grid = poc_eq_a19((20, 20), 100.0)
    scenario = Scenario(grid, SMALL, MissionConfig(minutes=6.0), sweep_width_m=287.0)
    result = run_pattern(scenario, "expanding-square", 16.0)
    # the flown track passes close to every waypoint of the first legs
    waypoints = result.plans[0][2][1:6]
    track = result.tracks[0, :, :2]
    for w in waypoints:
        assert np.linalg.norm(track - w, axis=1).min() < 60.0
    assert effective_sweep_width_m(200.0, 100.0) == pytest.approx(2 * (math.sqrt(200**2 - 50**2) - 50))


def _ramp(t_first_s):
    """A mission whose POS rises by 1/600 a second from 0 at t = 0 to 1 at 600 s."""
    times = np.arange(0.0, 601.0)
    return MissionResult(times, times / 600.0, t_first_s, np.zeros((1, len(times), 5)), [],
                         np.zeros((1, 1), bool), math.inf, np.zeros(0))


def test_time_to_pos_and_the_summary_on_known_curves():
    # POS first reaches 0.5 at t = 300 s: 4 min after a first reward at 60 s, 3 after one at 120 s
    early, late = _ramp(60.0), _ramp(120.0)
    assert time_to_pos_min(early, 0.5) == pytest.approx(4.0)
    assert time_to_pos_min(late, 0.5) == pytest.approx(3.0)
    assert math.isnan(time_to_pos_min(early, 1.01))
    assert pos_at_min(early, 2.0) == pytest.approx(180.0 / 600.0)  # 60 s + 2 min
    assert pos_at_min(early, 60.0) == 1.0  # after the end: the last value
    summary = summarise([early, late], 0.5, 2.0)
    assert summary["minutes_to_50pct"] == pytest.approx(3.5)
    assert summary["minutes_to_50pct_runs"] == [4.0, 3.0]
    assert summary["pos_at_2min"] == pytest.approx((180.0 + 240.0) / 2 / 600.0)
    # a run that never gets there makes the mean unknown, not the others' mean
    assert math.isnan(summarise([early, _ramp(60.0)], 1.01, 2.0)["minutes_to_101pct"])


def test_the_pattern_candidate_lets_a_weak_swarm_fly_the_pattern():
    """With two particles and no iteration (the warm start and one more), the MPC seeded
    with the expanding square's continuation collects within 3% of the gap-free square
    flown by the L1 law at the same airspeed (both 4 min, 24 x 24 cells); with a random
    second particle instead it collects far less."""
    from dataclasses import replace

    grid = poc_eq_a19((24, 24), 100.0)
    minutes = 4.0
    scenario = Scenario(grid, PlannerConfig(), MissionConfig(n_uavs=1, minutes=minutes))
    square = pos_at_min(run_pattern(scenario, "expanding-square", 22.0,
                                    spacing_m=effective_sweep_width_m(200.0, 100.0)), minutes)
    weak = PlannerConfig(pso=PSOConfig(particles=2, iterations=0))
    pos = {}
    for seed in ("expanding-square", None):
        result = simulate_mission(grid, MissionConfig(n_uavs=1, minutes=minutes),
                                  replace(weak, pattern_seed=seed), np.random.default_rng(0))
        pos[seed] = pos_at_min(result, minutes)
    assert pos["expanding-square"] >= 0.97 * square
    assert pos[None] < 0.8 * square


def test_patterns_split_over_aircraft_count_each_cell_once():
    """Two UAVs flying the split rings: the cells visited are the union of the cells
    covered along each UAV's track, and the POS is their reward, counted once."""
    from seacam.search.cost import covered_cells
    from seacam.search.mission import _grid_params, fly_patterns
    from seacam.search.patterns import split_pattern
    from seacam.search.vehicle import VehicleLimits, Wind

    grid = poc_eq_a19((24, 24), 100.0)
    routes = split_pattern("expanding-square", 2, 287.0, 2400.0)
    both = fly_patterns(grid, routes, 20.0, Wind(9.9, math.radians(45.0)), VehicleLimits(),
                        start_states(2, grid), 200.0, 60.0, stop_at_pos=0.6)
    each = []
    for i in range(2):
        visited = np.zeros(grid.rewards.size, dtype=np.uint8)
        covered_cells(np.ascontiguousarray(both.tracks[i, 1:, :2]), _grid_params(grid, 200.0),
                      grid.rewards.ravel(), visited)
        each.append(visited.reshape(grid.shape).astype(bool))
    union = each[0] | each[1]
    np.testing.assert_array_equal(both.visited, union)
    assert both.pos[-1] == pytest.approx(grid.rewards[union].sum(), rel=1e-12)
    assert both.pos[-1] >= 0.6 and np.any(each[0] & each[1])  # shared cells counted once
