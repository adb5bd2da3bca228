"""Cooperative multi-UAV search planning by model predictive control (thesis appendix A).

The IAMSAR area and POC map (:mod:`~seacam.search.area`), the coordinated-turn model in
wind (:mod:`~seacam.search.vehicle`), the MPC cost (:mod:`~seacam.search.cost`) solved
by PSO (:mod:`~seacam.search.pso`), cooperative missions (:mod:`~seacam.search.mission`),
the IAMSAR patterns (:mod:`~seacam.search.patterns`) and the files and pictures made from
them (:mod:`~seacam.search.export`, :mod:`~seacam.search.plots`); the experiment the
commands build from an operator's figures (:mod:`~seacam.search.scenario`). Guide:
docs/search.md.
"""

from __future__ import annotations

from pathlib import Path

from seacam.search.area import (SearchGrid, iamsar_table_a1, load_poc_map, poc_eq_a19,
                                poc_normal, search_effort_m2, square_grid, square_side_m,
                                sweep_width_from_camera, total_effort_m2)
from seacam.search.cost import CostContext, CostWeights
from seacam.search.experiment import Scenario, run_mpc, run_pattern, summarise
from seacam.search.mission import (MissionConfig, MissionResult, PlannerConfig, fly_waypoints,
                                   pos_at_min, simulate_mission, start_states, time_to_pos_min)
from seacam.search.patterns import expanding_square, parallel_track, sector_search
from seacam.search.pso import PSOConfig, PlanResult, solve
from seacam.search.vehicle import VehicleLimits, Wind, parse_wind, step

__all__ = [
    "SearchGrid", "iamsar_table_a1", "load_poc_map", "poc_eq_a19", "poc_normal",
    "search_effort_m2", "square_grid", "square_side_m", "sweep_width_from_camera",
    "total_effort_m2", "CostContext", "CostWeights", "Scenario", "run_mpc", "run_pattern",
    "summarise", "MissionConfig", "MissionResult", "PlannerConfig", "fly_waypoints",
    "pos_at_min", "simulate_mission", "start_states", "time_to_pos_min", "expanding_square",
    "parallel_track", "sector_search", "PSOConfig", "PlanResult", "solve", "VehicleLimits",
    "Wind", "parse_wind", "step", "demo_mission",
]

DEMO_DATUM = (63.70, 9.00)


def demo_mission(out_dir: Path, force: bool = True) -> dict:
    """A short three-UAV search for ``seacam demo``: 6 minutes of mission over the
    thesis area (48 x 48 cells, wind 9.9 m/s to 45 deg) with a lighter swarm (128
    particles, 20 iterations) to stay within ~30 s on one core. Writes
    ``search_map.png``, ``search_pos.png`` and ``search_mission.geojson`` into
    ``out_dir``; returns headline figures and the paths."""
    import numpy as np

    from seacam.geometry import LocalFrame
    from seacam.search.export import mission_geojson, write_json
    from seacam.search.plots import map_figure, pos_figure, save_figure

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    grid = poc_eq_a19()
    minutes = 6.0
    planner = PlannerConfig(pso=PSOConfig(particles=128, iterations=20))
    config = MissionConfig(n_uavs=3, minutes=minutes, record_plans_every=5)
    result = simulate_mission(grid, config, planner, np.random.default_rng(2019))
    frame = LocalFrame(*DEMO_DATUM)
    files = {
        "map": str(save_figure(map_figure(grid, result, title="3 UAVs, 6 min of MPC search"),
                               out_dir / "search_map.png", force)),
        "pos": str(save_figure(pos_figure({"MPC x3": [result]}, minutes),
                               out_dir / "search_pos.png", force)),
        "geojson": str(write_json(out_dir / "search_mission.geojson",
                                  mission_geojson(frame, grid, [result]), force)),
    }
    return {
        "uavs": 3,
        "mission_minutes": minutes,
        "pos_at_end": round(float(result.pos[-1]), 4),
        "minutes_to_first_reward_from_launch": round(result.t_first_s / 60.0, 2),
        "minutes_to_25pct": round(time_to_pos_min(result, 0.25), 2),
        "median_solve_ms": round(float(np.median(result.solve_ms)), 2),
        "min_separation_m": round(result.min_separation_m, 1),
        "files": files,
    }
