"""From an operator's figures to a search experiment (thesis A.3, A.7): the sweep width
and sensor radius, the IAMSAR effort and square area, its POC grid, and the
:class:`~seacam.search.experiment.Scenario` every run of ``seacam search`` flies.

The work each step may take is bounded here, so that no setting can ask for a grid or a
route larger than a machine holds: a refusal names the setting and the size it needed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from seacam.errors import BadInputError
from seacam.geometry.cameras import CameraSpec
from seacam.search.area import (SearchGrid, search_effort_m2, square_grid, square_side_m,
                                sweep_width_from_camera, total_effort_m2)
from seacam.search import drift as drifting
from seacam.search.drift import DriftParticles, drift_frame_wind
from seacam.search.experiment import Scenario
from seacam.search.mission import MissionConfig, PlannerConfig
from seacam.search.pso import PSOConfig
from seacam.search.vehicle import VehicleLimits, Wind
from seacam.validate import positive

__all__ = ["DEFAULT_SWEEP_WIDTH_M", "DEFAULT_SWEEP_ALTITUDE_M", "THESIS_SEARCH_ENDURANCE_MIN", "MAX_GRID_CELLS", "Sweep",
           "sweep_from_camera", "sweep", "AreaFigures", "area_figures", "check_grid_size", "area_grid",
           "Drift", "leeway_drift", "opendrift_datum", "opendrift_drift", "poc_horizon_s", "scenario"]

#: The thesis's sweep width W for the X8 with its infrared camera (A.7.2), m.
DEFAULT_SWEEP_WIDTH_M = 400.0
#: The altitude DEFAULT_SWEEP_WIDTH_M holds for: the thesis's IR camera
#: (``ir-640x480-7.5mm``, 580 x 435 m at 400 m) sees 400 m across at 275.7 m, metres.
DEFAULT_SWEEP_ALTITUDE_M = 275.7
#: A.7.2: T = 60 min for the X8.
THESIS_SEARCH_ENDURANCE_MIN = 60.0
#: The largest POC grid built (2000 x 2000 cells: 32 MB a copy; the planner keeps a few).
MAX_GRID_CELLS = 4_000_000


@dataclass(frozen=True)
class Sweep:
    """Sweep width W (A.3) and sensor radius R_e (A.4) of a search sensor, metres."""

    width_m: float
    sensor_radius_m: float

    def __post_init__(self):
        positive("sweep_width_m", self.width_m)
        positive("sensor_radius_m", self.sensor_radius_m)


def sweep_from_camera(camera: CameraSpec, altitude_m: float) -> Sweep:
    """The sweep of a nadir camera at ``altitude_m`` (metres above the sea): W is the
    across-track footprint, R_e the radius of the circle inscribed in the footprint (half
    its smaller side), as section A.4 defines the sensor radius."""
    return Sweep(*sweep_width_from_camera(camera, altitude_m))


def sweep(sweep_width_m: float | None = None, camera: CameraSpec | None = None,
          altitude_m: float | None = None, sensor_radius_m: float | None = None) -> Sweep:
    """The sweep from either a sweep width (R_e = W / 2) or a camera at an altitude
    (:func:`sweep_from_camera`; default W = 400 m); ``sensor_radius_m`` overrides R_e."""
    if camera is not None or altitude_m is not None:
        if sweep_width_m is not None:
            raise BadInputError("sweep_width_m", "give either a sweep width or a camera and altitude")
        if camera is None or altitude_m is None:
            raise BadInputError("camera", "a camera and its altitude go together")
        result = sweep_from_camera(camera, altitude_m)
    else:
        width = DEFAULT_SWEEP_WIDTH_M if sweep_width_m is None else positive("sweep_width_m", sweep_width_m)
        result = Sweep(width, width / 2.0)
    if sensor_radius_m is not None:
        result = Sweep(result.width_m, positive("sensor_radius_m", sensor_radius_m))
    return result


@dataclass(frozen=True)
class AreaFigures:
    """Search effort of one facility and of all (m^2, eqs. A.13-A.14), and the side of the
    square area they cover (m)."""

    effort_m2: float
    total_effort_m2: float
    side_m: float
    search_endurance_min: float


def area_figures(speed_mps: float, sweep_width_m: float, facilities: int = 1,
                 endurance_min: float | None = None,
                 search_endurance_min: float | None = None) -> AreaFigures:
    """IAMSAR effort and square area of ``facilities`` identical facilities.

    The search endurance T is 85 % of ``endurance_min`` (the on-scene endurance) if given,
    else ``search_endurance_min``, else the thesis's 60 min (A.7.2).
    """
    if endurance_min is not None and search_endurance_min is not None:
        raise BadInputError("endurance_min", "give the on-scene or the search endurance, not both")
    count = int(facilities)
    if count < 1:
        raise BadInputError("facilities", f"must be >= 1, got {facilities}")
    if endurance_min is not None:
        effort = search_effort_m2(speed_mps, endurance_min * 60.0, sweep_width_m)
    else:
        minutes = THESIS_SEARCH_ENDURANCE_MIN if search_endurance_min is None else search_endurance_min
        effort = search_effort_m2(speed_mps, minutes * 60.0, sweep_width_m, fraction=1.0)
    total = total_effort_m2([effort] * count)
    minutes_searched = effort / (speed_mps * sweep_width_m) / 60.0
    return AreaFigures(effort, total, square_side_m(total), minutes_searched)


def check_grid_size(rows: float, cols: float, cell_m: float) -> None:
    """Refuse a grid of more than MAX_GRID_CELLS cells, naming the memory it would need."""
    cells = float(rows) * float(cols)
    if not cells <= MAX_GRID_CELLS:
        need = cells * 8.0
        raise BadInputError("cell_m", f"{cell_m:g} m cells make a {rows:.0f} x {cols:.0f} grid "
                            f"({_bytes(need)} a copy); at most {MAX_GRID_CELLS:,} cells: use larger cells")


def _bytes(count: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if count < 1024.0 or unit == "EiB":
            return f"{count:.0f} {unit}" if unit == "B" else f"{count:.1f} {unit}"
        count /= 1024.0
    return f"{count:.1f} EiB"


def area_grid(side_m: float, cell_m: float = 100.0, poc_model: str = "a19") -> SearchGrid:
    """The POC grid of the square area of side ``side_m`` (:func:`~seacam.search.area.square_grid`),
    refused before it is built if it would exceed MAX_GRID_CELLS."""
    side, cell = positive("side_m", side_m), positive("cell_m", cell_m)
    count = max(1.0, round(side / cell))
    check_grid_size(count, count, cell)
    return square_grid(side, cell, poc_model)


@dataclass(frozen=True)
class Drift:
    """How the target moves: ``drift_ne`` (m/s), the mean drift whose frame the missions
    are flown in, and ``particles``, where the target may be in that frame over the
    mission (None: it stands still there, the grid's rewards); ``source`` says where it
    came from, for the reports."""

    drift_ne: tuple[float, float] = (0.0, 0.0)
    particles: DriftParticles | None = None
    source: str = "fixed"


#: Times of a leeway drift's particle positions (straight lines in between), s apart at most.
LEEWAY_STEP_S = 60.0
#: Particles of a leeway drift by default.
LEEWAY_PARTICLES = 20_000


def poc_horizon_s(minutes: float, max_approach_s: float = 900.0) -> float:
    """How long after launch a drifting target is followed: the longest approach to the
    area plus the mission, s."""
    return positive("minutes", minutes) * 60.0 + max_approach_s


def leeway_drift(grid: SearchGrid, wind: Wind, target: str, current_speed_mps: float = 0.0,
                 current_to_deg: float = 0.0, diffusivity_m2ps: float = 0.0, horizon_s: float = 2100.0,
                 particles: int = LEEWAY_PARTICLES, seed: int = 0) -> Drift:
    """The drift of ``target`` (seacam.search.drift.TARGETS) in ``wind`` and the current:
    flown in the frame of its mean drift, where ``particles`` drawn from the launch map
    ``grid.rewards`` spread by the leeway's scatter, right and left of downwind, and by
    the diffusivity, over ``horizon_s``; a ``fixed`` target does not move."""
    mean = drifting.drift_velocity_ne(wind, current_speed_mps, current_to_deg, target)
    if target == "fixed":
        return Drift()
    steps = min(int(math.ceil(horizon_s / LEEWAY_STEP_S)) + 1, drifting.MAX_PARTICLE_STEPS // max(int(particles), 1))
    times = np.linspace(0.0, horizon_s, max(steps, 2))  # coarser for many particles: the scatter stays exact
    current = mean - drifting.leeway_ne(wind, target)
    cloud = drifting.leeway_particles(grid, times, wind, drifting.LEEWAY[target], current, diffusivity_m2ps,
                                      frame_drift_ne=mean, count=particles, seed=seed)
    return Drift((float(mean[0]), float(mean[1])), cloud, f"{target} leeway ({drifting.LEEWAY[target].name})")


def opendrift_datum(path: Path, offset_s: float = 0.0) -> tuple[float, float]:
    """The centroid (lat, lon degrees) of an OpenDrift run's particles ``offset_s`` into
    the run: the datum of a search launched then."""
    from seacam.geometry import LocalFrame

    trajectories = drifting.read_trajectories(path)
    first = np.flatnonzero(np.isfinite(trajectories.lat_deg).any(axis=0))[0]
    frame = LocalFrame(float(np.nanmean(trajectories.lat_deg[:, first])),
                       float(np.nanmean(trajectories.lon_deg[:, first])))
    centre, _ = drifting.mean_drift_ne(trajectories, frame, offset_s, 0.0)
    lat, lon = frame.destination(math.atan2(centre[1], centre[0]), float(np.hypot(*centre)))
    return float(lat), float(lon)


def opendrift_drift(path: Path, datum: tuple[float, float], side_m: float, cell_m: float, offset_s: float,
                    horizon_s: float) -> tuple[SearchGrid, Drift]:
    """The search grid (the square of ``side_m`` around ``datum``, lat and lon degrees)
    and the drift of an OpenDrift run's particles: flown in the frame of their mean drift
    over the mission; the grid's rewards are the particles at launch, ``offset_s`` into
    the run."""
    from seacam.geometry import LocalFrame

    trajectories = drifting.read_trajectories(path)
    frame = LocalFrame(*datum)
    _, velocity = drifting.mean_drift_ne(trajectories, frame, offset_s, horizon_s)
    square = area_grid(side_m, cell_m)
    cloud = drifting.opendrift_particles(trajectories, frame, offset_s, velocity)
    launch = cloud.poc_map(square, 0.0)
    if not launch.sum() > 0:
        raise BadInputError("drift_netcdf", f"no particle lies in the {side_m / 1000:.2f} km search area around "
                                            f"{datum[0]:.5f},{datum[1]:.5f} at launch")
    grid = SearchGrid(launch, square.cell_m, square.origin_ne)
    return grid, Drift((float(velocity[0]), float(velocity[1])), cloud, f"OpenDrift particles ({Path(path).name})")


def scenario(grid: SearchGrid, sweep_: Sweep, wind: Wind, n_uavs: int = 3, minutes: float = 20.0,
             pso: PSOConfig | None = None, limits: VehicleLimits | None = None,
             separation_m: float = 100.0, delay_s: float = 0.4, drift_ne=(0.0, 0.0),
             target: DriftParticles | None = None) -> Scenario:
    """The experiment flown by ``search simulate`` and ``search compare``: planner, mission
    and area, checked together (the sensor must cover a cell; the wind must stay below the
    minimum airspeed, eq. A.3). ``drift_ne`` (m/s): the target's drift
    (:func:`seacam.search.drift.drift_velocity_ne`); the missions are flown in the frame
    drifting with the POC map, in the wind ``wind - drift``; ``target``, the particles
    of a target that still moves in that frame (:class:`Drift`)."""
    limits = VehicleLimits() if limits is None else limits
    pso = PSOConfig() if pso is None else pso
    radius = sweep_.sensor_radius_m
    if radius <= grid.cell_m / math.sqrt(2.0):
        raise BadInputError("sensor_radius_m", f"{radius:g} m cannot cover a {grid.cell_m:g} m cell "
                            f"(needs > cell / sqrt 2 = {grid.cell_m / math.sqrt(2):.1f} m)")
    planner = PlannerConfig(sensor_radius_m=radius, separation_m=separation_m, pso=pso, limits=limits)
    drift = (float(drift_ne[0]), float(drift_ne[1]))
    if any(drift):
        wind = drift_frame_wind(wind, drift)
    mission = MissionConfig(n_uavs=n_uavs, minutes=minutes, wind=wind, delay_s=delay_s, target=target)
    limits.check_wind(mission.wind)
    return Scenario(grid, planner, mission, sweep_.width_m, drift)
