"""Repeated, seeded missions and their summary figures (thesis A.8): MPC with I UAVs and
the pattern baselines, over the same area, start and wind."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from seacam.errors import BadInputError
from seacam.search.area import SearchGrid
from seacam.search.mission import (MissionConfig, MissionResult, PlannerConfig, fly_patterns,
                                   pos_at_min, simulate_mission, start_states, time_to_pos_min)
from seacam.search.patterns import expanding_square, parallel_track, sector_search, split_pattern

__all__ = ["Scenario", "run_mpc", "run_pattern", "pattern_waypoints", "summarise"]


@dataclass(frozen=True)
class Scenario:
    """Area, planner and mission settings shared by every run of an experiment."""

    grid: SearchGrid
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    mission: MissionConfig = field(default_factory=MissionConfig)
    sweep_width_m: float = 400.0
    #: Drift of the target (m/s, north and east). Non-zero: ``mission.wind`` is the wind
    #: of the frame drifting with the POC map (seacam.search.drift), where every run is
    #: flown; results come back in the earth frame.
    drift_ne: tuple[float, float] = (0.0, 0.0)

    def earth(self, result: MissionResult) -> MissionResult:
        """``result`` (flown in the drifting frame) in the earth frame."""
        if not any(self.drift_ne):
            return result
        from seacam.search.drift import to_earth

        return to_earth(result, self.drift_ne, self.planner.ts_s, self.mission.wind)


def run_mpc(scenario: Scenario, n_uavs: int, runs: int, seed: int = 0, progress=None,
            stop_at_pos: float | None = None, first: int = 0) -> list[MissionResult]:
    """``runs`` MPC missions of ``n_uavs`` UAVs, runs ``first`` to ``first + runs - 1``;
    run k is seeded with (seed, n_uavs, k).

    ``progress(run, done_s, total_s)`` is called once per cycle.
    """
    if int(runs) < 1:
        raise BadInputError("runs", f"must be >= 1, got {runs}")
    config = replace(scenario.mission, n_uavs=int(n_uavs), stop_at_pos=stop_at_pos)
    results = []
    for k in range(int(first), int(first) + int(runs)):
        rng = np.random.default_rng([int(seed), int(n_uavs), k])
        callback = None if progress is None else (lambda d, t, k=k: progress(k, d, t))
        results.append(scenario.earth(simulate_mission(scenario.grid, config, scenario.planner, rng,
                                                       progress=callback)))
    return results


def pattern_waypoints(kind: str, grid: SearchGrid, spacing_m: float,
                      start_ne=None) -> np.ndarray:
    """Waypoints of a baseline over ``grid``: ``expanding-square`` (legs up to the side),
    ``sector`` (radius = half the side) or ``parallel`` (starting at the corner nearest
    to ``start_ne``)."""
    side = max(grid.size_m)
    if kind == "expanding-square":
        return expanding_square(spacing_m, side)
    if kind == "sector":
        return sector_search(side / 2.0)
    if kind == "parallel":
        corner = "se"
        if start_ne is not None:
            corner = ("n" if start_ne[0] > 0 else "s") + ("e" if start_ne[1] > 0 else "w")
        return parallel_track(spacing_m, grid.origin_ne, grid.size_m, start_corner=corner)
    raise BadInputError("pattern", f"must be expanding-square, sector or parallel, got {kind!r}")


def run_pattern(scenario: Scenario, kind: str, airspeed_mps: float, spacing_m: float | None = None,
                stop_at_pos: float | None = None, uavs: int = 1) -> MissionResult:
    """Fly a baseline from the MPC's starts (to the datum first for the square and the
    sector), with the same model, wind and coverage rule; deterministic. One UAV flies
    :func:`pattern_waypoints`; ``uavs`` > 1 fly the pattern split over them
    (:func:`seacam.search.patterns.split_pattern`, UAV k from the k-th start). With a
    drifting target the pattern drifts with the datum (IAMSAR: the datum is updated for
    drift)."""
    starts = start_states(int(uavs), scenario.grid)
    spacing = scenario.sweep_width_m if spacing_m is None else spacing_m
    if int(uavs) == 1:
        routes = [pattern_waypoints(kind, scenario.grid, spacing, starts[0, :2])]
    else:
        routes = split_pattern(kind, int(uavs), spacing, max(scenario.grid.size_m))
    label = f"{kind} S={spacing:.0f} m" + (f" x{int(uavs)}" if int(uavs) > 1 else "")
    return scenario.earth(fly_patterns(scenario.grid, routes, airspeed_mps, scenario.mission.wind,
                                       scenario.planner.limits, starts, scenario.planner.sensor_radius_m,
                                       scenario.mission.minutes, scenario.mission.sim_dt_s,
                                       label=label, stop_at_pos=stop_at_pos,
                                       drift_target=scenario.mission.target))


def summarise(results: list[MissionResult], level: float = 0.5, minutes: float = 20.0) -> dict:
    """Mean (and per-run) minutes to ``level`` POS and POS at ``minutes``."""
    times = [time_to_pos_min(r, level) for r in results]
    pos = [pos_at_min(r, minutes) for r in results]
    solve = np.concatenate([r.solve_ms for r in results]) if results else np.zeros(0)

    def mean(values):
        finite = [v for v in values if math.isfinite(v)]
        return float(np.mean(finite)) if len(finite) == len(values) and finite else float("nan")

    return {
        "runs": len(results),
        f"minutes_to_{int(level * 100)}pct": mean(times),
        f"minutes_to_{int(level * 100)}pct_runs": [round(t, 3) if math.isfinite(t) else None for t in times],
        f"pos_at_{minutes:g}min": float(np.mean(pos)),
        f"pos_at_{minutes:g}min_runs": [round(p, 4) for p in pos],
        "mean_airspeed_mps": float(np.mean([r.mean_airspeed_mps for r in results])),
        "min_separation_m": float(min(r.min_separation_m for r in results)),
        "infeasible_plans": int(sum(r.infeasible_plans for r in results)),
        "median_solve_ms": float(np.median(solve)) if solve.size else None,
    }
