"""Particle Swarm Optimisation of one UAV's airspeed and roll sequence (thesis A.5.1, A.7.4).

Standard global-best PSO over the 2K-vector (u_v0, u_phi0, ..., u_v,K-1, u_phi,K-1):
``v <- w v + c1 r1 (pbest - x) + c2 r2 (gbest - x)``, ``x <- clip(x + v)``, with the
thesis's 384 particles, 35 iterations and c1 = c2 = 1; the inertia ``w`` (0.7) is not
given in the thesis and is our choice. Particles start uniform within the bounds; one
particle is the warm start (the previous plan shifted one step), and candidate plans
(``seeds``: the mission passes the continuation of an IAMSAR pattern) take the next ones,
so the swarm returns nothing worse than the best of them. The random numbers come
from an explicit xorshift64* stream seeded from the caller's ``rng``, so a seed fixes the
plan. ``time_budget_s`` runs as many iterations as fit in the budget (A.7.5's proposal).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from seacam.errors import BadInputError
from seacam.search._kernels import _evaluate_many, _init_swarm, _iterate
from seacam.search.cost import CostContext

__all__ = ["PSOConfig", "PlanResult", "solve", "shift_warm_start"]


@dataclass(frozen=True)
class PSOConfig:
    """Swarm size, iterations, coefficients; ``time_budget_s`` switches to the
    time-bounded mode (at most ``max_iterations`` then)."""

    particles: int = 384
    iterations: int = 35
    inertia: float = 0.7
    c_local: float = 1.0
    c_global: float = 1.0
    time_budget_s: float | None = None
    max_iterations: int = 10000

    def __post_init__(self):
        if int(self.particles) < 2:
            raise BadInputError("particles", f"must be >= 2, got {self.particles}")
        if int(self.iterations) < 0:
            raise BadInputError("iterations", f"must be >= 0, got {self.iterations}")
        if self.time_budget_s is not None and not self.time_budget_s > 0:
            raise BadInputError("time_budget_s", f"must be > 0, got {self.time_budget_s}")


@dataclass(frozen=True)
class PlanResult:
    """controls (K, 2): airspeed m/s, roll rad; cost; iterations run; wall time (s);
    feasible: the plan keeps r_c from every other plan."""

    controls: np.ndarray
    cost: float
    iterations: int
    elapsed_s: float
    feasible: bool


def shift_warm_start(controls: np.ndarray, steps: int = 1) -> np.ndarray:
    """Previous plan (K, 2) shifted ``steps`` ahead, its last control repeated."""
    controls = np.asarray(controls, float)
    if steps <= 0:
        return controls.copy()
    steps = min(steps, controls.shape[0])
    return np.concatenate([controls[steps:], np.repeat(controls[-1:], steps, axis=0)])


def _fallbacks(lo, hi, steps):
    """Constant-control escape plans tried if the swarm's best breaks the separation."""
    plans = []
    for speed in (lo[0], 0.5 * (lo[0] + hi[0]), hi[0]):
        for frac in (-1.0, -0.5, 0.0, 0.5, 1.0):
            plans.append(np.tile([speed, frac * hi[1]], steps))
    return np.array(plans)


def solve(context: CostContext, bounds, config: PSOConfig, rng: np.random.Generator,
          warm_start: np.ndarray | None = None, seeds: np.ndarray | None = None) -> PlanResult:
    """Minimise the cost of ``context`` over the control sequence.

    Parameters
    ----------
    context : CostContext
    bounds : ((v_min, v_max), (phi_min, phi_max)) in m/s and rad
    config : PSOConfig
    rng : numpy Generator (seeds the swarm's random stream)
    warm_start : (K, 2) optional, placed as particle 0 (clipped to the bounds)
    seeds : (S, K, 2) optional candidate plans placed as particles 1..S (clipped), e.g.
        the continuation of a search pattern: the swarm starts from them and keeps the
        best, so the plan returned costs at most the cheapest of them
    """
    start = time.perf_counter()
    steps = context.steps
    (v_lo, v_hi), (p_lo, p_hi) = bounds
    lo = np.tile([v_lo, p_lo], steps).astype(np.float64)
    hi = np.tile([v_hi, p_hi], steps).astype(np.float64)
    n_part = int(config.particles)
    x = np.empty((n_part, 2 * steps))
    v = np.empty_like(x)
    rng_state = np.array([rng.integers(1, 2**63 - 1)], dtype=np.uint64)
    _init_swarm(x, v, lo, hi, rng_state)
    if warm_start is not None:
        x[0] = np.clip(np.asarray(warm_start, float).ravel(), lo, hi)
        v[0] = 0.0
    if seeds is not None:
        seeds = np.asarray(seeds, float).reshape(-1, 2 * steps)[: n_part - 1]
        x[1:1 + len(seeds)] = np.clip(seeds, lo, hi)
        v[1:1 + len(seeds)] = 0.0
    costs = np.empty(n_part)
    ctx = context.kernel_args
    _evaluate_many(x, costs, *ctx)
    best_x = x.copy()
    best_cost = costs.copy()
    g_index = np.array([int(np.argmin(best_cost))], dtype=np.int64)
    coeffs = np.array([config.inertia, config.c_local, config.c_global], dtype=np.float64)
    iterations = 0
    if config.time_budget_s is None:
        _iterate(x, v, best_x, best_cost, g_index, int(config.iterations), lo, hi, coeffs,
                 rng_state, costs, *ctx)
        iterations = int(config.iterations)
    else:
        budget = float(config.time_budget_s)
        slowest = 0.0
        while iterations < config.max_iterations:
            now = time.perf_counter()
            if now - start + slowest > budget:
                break
            _iterate(x, v, best_x, best_cost, g_index, 1, lo, hi, coeffs, rng_state, costs, *ctx)
            slowest = max(slowest, time.perf_counter() - now)
            iterations += 1
    best = best_x[g_index[0]].copy()
    cost = float(best_cost[g_index[0]])
    feasible = context.separation_ok(best)
    if not feasible:
        candidates = _fallbacks(lo[:2], hi[:2], steps)
        ok = [c for c in candidates if context.separation_ok(c)]
        if ok:
            ok = np.array(ok)
            ok_costs = context.evaluate(ok)
            best = ok[int(np.argmin(ok_costs))].copy()
            cost = float(ok_costs.min())
            feasible = True
    elapsed = time.perf_counter() - start
    if not math.isfinite(cost):
        cost = float("inf")
    return PlanResult(best.reshape(steps, 2), cost, iterations, elapsed, feasible)
