"""PSO: determinism, time budget, and plans that keep the separation."""

import math
import time

import numpy as np

from seacam.search.area import poc_eq_a19
from seacam.search.cost import CostContext, CostWeights, plan_states
from seacam.search.pso import PSOConfig, shift_warm_start, solve
from seacam.search.vehicle import Wind

BOUNDS = ((12.0, 22.0), (-math.pi / 4, math.pi / 4))
WIND = Wind(9.9, math.radians(45.0))
R_C = 100.0
SLACK_S = 0.05  # one iteration of 64 particles takes ~1 ms; allow for a loaded machine


def _context(grid, state, others, steps=10):
    return CostContext(grid, np.zeros(grid.shape, bool), state, [16.0, 0.0], others, steps, 1.0,
                       WIND, 200.0, R_C, CostWeights())


def test_same_seed_same_plan_and_different_seed_different_plan():
    grid = poc_eq_a19()
    context = _context(grid, np.array([-1500.0, 1500.0, 2.3]), np.zeros((0, 10, 2)))
    config = PSOConfig(particles=64, iterations=10)
    a = solve(context, BOUNDS, config, np.random.default_rng(5))
    b = solve(context, BOUNDS, config, np.random.default_rng(5))
    c = solve(context, BOUNDS, config, np.random.default_rng(6))
    np.testing.assert_array_equal(a.controls, b.controls)
    assert a.cost == b.cost
    assert not np.array_equal(a.controls, c.controls)
    assert np.all(a.controls[:, 0] >= 12.0) and np.all(a.controls[:, 0] <= 22.0)
    assert np.all(np.abs(a.controls[:, 1]) <= math.pi / 4 + 1e-12)


def test_warm_start_is_never_worse_than_the_shifted_plan():
    grid = poc_eq_a19()
    context = _context(grid, np.array([0.0, 0.0, 0.0]), np.zeros((0, 10, 2)))
    warm = np.tile([20.0, 0.3], (10, 1))
    result = solve(context, BOUNDS, PSOConfig(particles=16, iterations=3), np.random.default_rng(1),
                   warm_start=warm)
    assert result.cost <= context.evaluate(warm.reshape(1, -1))[0]
    shifted = shift_warm_start(np.arange(20.0).reshape(10, 2))
    np.testing.assert_array_equal(shifted[:-1], np.arange(2.0, 20.0).reshape(9, 2))
    np.testing.assert_array_equal(shifted[-1], [18.0, 19.0])


def test_time_bounded_mode_returns_within_budget():
    grid = poc_eq_a19()
    context = _context(grid, np.array([0.0, 0.0, 0.0]), np.zeros((0, 10, 2)))
    budget = 0.1
    config = PSOConfig(particles=64, time_budget_s=budget)
    solve(context, BOUNDS, config, np.random.default_rng(0))  # compiled already; warm caches
    start = time.perf_counter()
    result = solve(context, BOUNDS, config, np.random.default_rng(0))
    elapsed = time.perf_counter() - start
    assert result.iterations >= 1
    assert result.elapsed_s <= budget + SLACK_S
    assert elapsed <= budget + SLACK_S


def test_plans_never_break_the_separation():
    """Other UAVs fly straight through the space this UAV can reach; across many seeds,
    wherever some plan can keep r_c (found by sampling 3000 random plans), the returned
    plan keeps r_c from them at every step (checked independently)."""
    grid = poc_eq_a19()
    steps = 10
    rng = np.random.default_rng(2024)
    tested = 0
    for seed in range(100):
        state = np.array([*rng.uniform(-1000, 1000, 2), rng.uniform(-math.pi, math.pi)])
        others = []
        for _ in range(2):
            # an intruder passing within 0-150 m of our start, from a random direction
            course = rng.uniform(-math.pi, math.pi)
            start = state[:2] + rng.uniform(-150, 150, 2) + 150.0 * np.array(
                [math.cos(course), math.sin(course)]) * -1
            start = np.array([*start, course])
            path = plan_states(start, np.tile([16.0, 0.0], steps), 1.0, 9.9, math.radians(45))
            others.append(path[1:, :2])
        others = np.array(others)
        gaps0 = np.linalg.norm(others[:, 0] - state[:2], axis=-1)
        if np.any(gaps0 < R_C + 40.0):
            continue  # no plan can escape an intruder already on top of us
        context = _context(grid, state, others, steps)
        samples = np.empty((3000, 2 * steps))
        samples[:, 0::2] = rng.uniform(12, 22, (3000, steps))
        samples[:, 1::2] = rng.uniform(-math.pi / 4, math.pi / 4, (3000, steps))
        if not np.any(context.evaluate(samples) < 1e14):
            continue  # the intruders leave no way out
        tested += 1
        result = solve(context, BOUNDS, PSOConfig(particles=48, iterations=8),
                       np.random.default_rng(seed))
        states = plan_states(state, result.controls, 1.0, 9.9, math.radians(45))
        gaps = np.linalg.norm(states[None, 1:, :2] - others, axis=-1)
        assert result.feasible, seed
        assert gaps.min() >= R_C, (seed, gaps.min())
    assert tested >= 25


def test_a_seed_candidate_bounds_the_plan_and_a_swarm_without_it_does_worse():
    """The pattern candidate (``seeds``): the plan returned costs at most the seed's cost;
    a swarm of the same size and random stream without it misses so good a plan."""
    grid = poc_eq_a19()
    context = _context(grid, np.array([-300.0, 300.0, 2.3]), np.zeros((0, 10, 2)))
    rng = np.random.default_rng(9)
    pool = np.column_stack([rng.uniform(12, 22, (4000, 10)), rng.uniform(-0.78, 0.78, (4000, 10))])
    pool = pool.reshape(4000, 2, 10).transpose(0, 2, 1).reshape(4000, 20)
    best = pool[int(np.argmin(context.evaluate(pool)))]
    seed_cost = context.evaluate(best[None])[0]
    config = PSOConfig(particles=4, iterations=2)
    seeded = solve(context, BOUNDS, config, np.random.default_rng(1), seeds=best.reshape(1, 10, 2))
    plain = solve(context, BOUNDS, config, np.random.default_rng(1))
    assert seeded.cost <= seed_cost
    assert plain.cost > seed_cost
