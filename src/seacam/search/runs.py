"""The seeded missions of ``search simulate`` and ``search compare`` on the shared batch
runner (:mod:`seacam.io.batch`).

Each Monte-Carlo run (MPC with I UAVs, run k, seeded with (seed, I, k) as
:func:`~seacam.search.experiment.run_mpc` seeds it) is one :class:`~seacam.io.batch.Item`.
Its row of figures goes into the runs table and its record (POS curve, solve times and,
for the run whose map and plans are drawn, its tracks) into the journal the moment it
finishes: a killed simulation resumes from there without losing or repeating a run, a
rerun with other settings is refused naming the option, and ``--workers`` /
``--scheduler`` fly the runs on Dask with the same rows. The results handed back are
always rebuilt from the records, so a resumed run and an uninterrupted one write the
same files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from seacam.io.batch import BatchOptions, BatchResult, Item, ItemResult, Table, run_batch
from seacam.io.manifest import Manifest
from seacam.search.experiment import Scenario, run_mpc
from seacam.search.mission import MissionResult, pos_at_min, time_to_pos_min

__all__ = ["RUNS_HEADER", "MissionRun", "RunsContext", "mpc_runs", "run_missions", "mission_record",
           "mission_from_record"]

#: The runs table: one row per seeded mission (its figures; no wall-clock times, so the
#: rows are the same wherever the runs are flown).
RUNS_HEADER = ["profile", "uavs", "run", "seed", "minutes_to_50pct", "pos_at_min", "mean_airspeed_mps",
               "min_separation_m", "infeasible_plans"]


@dataclass(frozen=True)
class MissionRun:
    """One seeded MPC mission: ``uavs`` UAVs, run ``k`` of ``seed``; ``keep_tracks``: its
    record keeps the tracks, plans and visited cells (the run whose map is drawn)."""

    uavs: int
    k: int
    seed: int
    keep_tracks: bool = False

    @property
    def label(self) -> str:
        return f"MPC x{self.uavs}"

    @property
    def name(self) -> str:
        return f"{self.label} run {self.k}"


@dataclass
class RunsContext:
    """What every run shares: the scenario, the minutes POS is read at and, in this
    process only, ``progress(run, done_s, total_s)`` (not sent to Dask workers)."""

    scenario: Scenario
    minutes: float
    progress: Callable | None = None

    def __getstate__(self):
        return {"scenario": self.scenario, "minutes": self.minutes, "progress": None}


def mpc_runs(counts, runs: int, seed: int, tracks_of_first: bool = False) -> list[MissionRun]:
    """The runs of each UAV count in ``counts``, k = 0..runs-1; the first run of each
    count keeps its tracks with ``tracks_of_first``."""
    return [MissionRun(int(n), k, int(seed), tracks_of_first and k == 0) for n in counts for k in range(int(runs))]


def mission_record(result: MissionResult, keep_tracks: bool) -> dict:
    """A MissionResult as JSON-able data (floats kept exactly): the POS curve and
    figures, and with ``keep_tracks`` the tracks, plans and visited cells."""
    record = {"label": result.label, "times_s": result.times_s, "pos": result.pos, "t_first_s": result.t_first_s,
              "uavs": int(result.tracks.shape[0]), "mean_airspeed_mps": result.mean_airspeed_mps,
              "min_separation_m": result.min_separation_m if math.isfinite(result.min_separation_m) else None,
              "solve_ms": result.solve_ms, "infeasible_plans": int(result.infeasible_plans)}
    if keep_tracks:
        record.update(tracks=result.tracks, plans=[[t0, uav, path] for t0, uav, path in result.plans],
                      visited=np.asarray(result.visited, np.uint8))
    return record


def mission_from_record(record: dict, grid_shape) -> MissionResult:
    """The MissionResult of :func:`mission_record`. Without its tracks, a run keeps only
    its mean airspeed (in every sample's airspeed; positions NaN) and no visited cells."""
    times = np.asarray(record["times_s"], float)
    if "tracks" in record:
        tracks = np.asarray(record["tracks"], float)
        plans = [(float(t0), int(uav), np.asarray(path, float)) for t0, uav, path in record["plans"]]
        visited = np.asarray(record["visited"], bool)
    else:
        tracks = np.full((int(record["uavs"]), times.size, 5), np.nan)
        tracks[:, :, 3] = record["mean_airspeed_mps"]
        plans, visited = [], np.zeros(tuple(grid_shape), bool)
    separation = record["min_separation_m"]
    return MissionResult(times, np.asarray(record["pos"], float), float(record["t_first_s"]), tracks, plans, visited,
                         math.inf if separation is None else float(separation),
                         np.asarray(record["solve_ms"], float), int(record["infeasible_plans"]), label=record["label"])


def _fly(context: RunsContext, run: MissionRun, previous) -> ItemResult:
    """One item: the mission of ``run``, its row and its record."""
    progress = context.progress
    callback = None if progress is None else (lambda k, done, total: progress(run, done, total))
    result = run_mpc(context.scenario, run.uavs, 1, run.seed, progress=callback, first=run.k)[0]
    row = [run.label, run.uavs, run.k, run.seed, time_to_pos_min(result, 0.5), pos_at_min(result, context.minutes),
           result.mean_airspeed_mps, result.min_separation_m, result.infeasible_plans]
    return ItemResult(([row],), mission_record(result, run.keep_tracks))


def run_missions(scenario: Scenario, runs: list[MissionRun], minutes: float, table: Path, manifest: Manifest,
                 options: BatchOptions = BatchOptions(), progress=None) -> tuple[dict[str, list[MissionResult]],
                                                                                BatchResult]:
    """Fly ``runs`` as a batch whose runs table is ``table`` (its journal and manifest
    beside it); returns the results per profile label (in run order) and the batch's
    result. ``progress(run, done_s, total_s)``: per cycle, for runs flown in this process."""
    items = [Item(run.name, run) for run in runs]
    result = run_batch(items, _fly, RunsContext(scenario, float(minutes), progress), [Table(Path(table), RUNS_HEADER)],
                       manifest, options)
    curves: dict[str, list[MissionResult]] = {}
    for run in runs:
        if run.name in result.info:
            curves.setdefault(run.label, []).append(mission_from_record(result.info[run.name], scenario.grid.shape))
    return curves, result
