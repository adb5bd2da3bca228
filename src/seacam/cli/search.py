"""``seacam search``: IAMSAR area, search patterns as missions, simulated MPC searches and
their comparison with the patterns (thesis appendix A). Parsing and printing only: the
area, sweep and scenario are built by :mod:`seacam.search.scenario`."""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from seacam.cli import options as opt
from seacam.errors import BadInputError
from seacam.io import dumps_json
from seacam.io.atomic import check_writable_folder
from seacam.io.manifest import Manifest, file_sha256
from seacam.search.runs import mpc_runs, run_missions
from seacam.search import scenario as setup
from seacam.search.mission import MAX_MISSION_MIN
from seacam.search.patterns import PATTERNS
from seacam.search.drift import MAX_PARTICLES, TARGETS
from seacam.search.plans import PLAN_TOLERANCE_M, route_lengths_over_endurance, track_routes, write_plans
from seacam.search.scenario import LEEWAY_PARTICLES

app = typer.Typer(help="Cooperative multi-UAV search planning by MPC (appendix A).",
                  no_args_is_help=True)

MAX_SIDE_M = 1_000_000.0  # 1000 km: the local north-east plane of a datum stays exact well beyond
MAX_RUNS = 1000
#: The table of seeded runs in --out (its journal and manifest beside it: a killed run resumes).
RUNS_TABLE = "runs.csv"
#: The flown MPC track becomes waypoints within this distance of it (simulate's plans), m.
#: Room the geofence leaves around the area and the take-off points of MPC plans, m.

#: Old spellings every search verb still accepts (hidden; the same meaning).
_OLD = {"--speed": "--speed-mps", "--sweep-width": "--sweep-width-m", "--altitude": "--altitude-m",
        "--cell": "--cell-m", "--spacing": "--spacing-m", "--side": "--side-m", "--radius": "--radius-m",
        "--minutes": "--duration-min", "--sensor-radius": "--sensor-radius-m",
        "--separation": "--separation-m", "--delay": "--delay-s",
        "--airspeed-min": "--airspeed-min-mps", "--airspeed-max": "--airspeed-max-mps",
        "--pattern-airspeed": "--pattern-airspeed-mps"}

# field names of seacam.search -> the flags that set them, for errors the library raises
_FLAGS = {"speed_mps": "--speed-mps", "sweep_width_m": "--sweep-width-m", "altitude_m": "--altitude-m",
          "cell_m": "--cell-m", "spacing_m": "--spacing-m", "side_m": "--side-m", "radius_m": "--radius-m",
          "minutes": "--duration-min", "sensor_radius_m": "--sensor-radius-m",
          "separation_m": "--separation-m", "delay_s": "--delay-s", "endurance_s": "--endurance-min",
          "endurance_min": "--endurance-min", "airspeed_min_mps": "--airspeed-min-mps",
          "airspeed_max_mps": "--airspeed-max-mps", "roll_max_deg": "--roll-max-deg", "wind": "--wind-speed-mps",
          "uavs": "--uavs", "runs": "--runs", "particles": "--particles", "iterations": "--iterations",
          "time_budget_s": "--time-budget-ms", "camera": "--camera", "poc_model": "--poc-model",
          "datum": "--datum", "pattern": "--kind", "facilities": "--facilities", "poc_map": "--poc-map",
          "airspeed_mps": "--pattern-airspeed-mps", "current_speed_mps": "--current-speed-mps",
          "current_to_deg": "--current-to-deg", "target": "--target", "drift_netcdf": "--drift-netcdf",
          "offset_s": "--drift-offset-min", "diffusivity_m2ps": "--diffusivity-m2ps",
          "drift_particles": "--drift-particles",
          "start": "--airspeed-min-mps/--airspeed-max-mps/--roll-max-deg",
          "waypoints": "--pattern-airspeed-mps/--roll-max-deg"}


class _Flags:
    """Context: a BadInputError from the library names the flag that set the field."""

    def __enter__(self):
        return self

    def __exit__(self, kind, error, trace):
        if isinstance(error, BadInputError) and error.field in _FLAGS:
            raise BadInputError(_FLAGS[error.field], error.problem, error.where) from None
        return False


# ------------------------------------------------------------------------- shared options
def _speed():
    return opt.number_option(16.0, "--speed-mps", "Search speed V, m/s.", 0.0, 100.0, open_low=True)


def _sweep_width():
    return opt.number_option(None, "--sweep-width-m", "Sweep width W, m (default 400).", 0.0, 100_000.0,
                             open_low=True)


def _camera_altitude(default=None, help="Camera altitude for --camera, metres above mean sea level."):
    return opt.number_option(default, "--altitude-m", help, 0.0, opt.MAX_ALTITUDE_M, open_low=True)


def _cell():
    return opt.number_option(100.0, "--cell-m", "Cell width r_e, m.", 0.0, 100_000.0, open_low=True)


def _endurance():
    return opt.number_option(None, "--endurance-min", "On-scene endurance, min (85% is searched).",
                             0.0, MAX_MISSION_MIN, open_low=True)


def _search_endurance():
    return opt.number_option(None, "--search-endurance-min", "Search endurance T, min (default 60, A.7.2).",
                             0.0, MAX_MISSION_MIN, open_low=True)


def _duration():
    return opt.number_option(20.0, "--duration-min", "Mission minutes after the first reward.",
                             0.0, MAX_MISSION_MIN, open_low=True)


def _wind_speed():
    return opt.number_option(9.9, "--wind-speed-mps", "Wind speed, m/s (below the minimum airspeed).", 0.0, 100.0)


def _wind_from():
    return opt.number_option(225.0, "--wind-from-deg",
                             "Where the wind comes FROM, degrees clockwise from north (225: the thesis's "
                             "wind blowing to 45 deg).", -360.0, 360.0)


def _legacy_wind():
    return typer.Option(None, "--wind", hidden=True, help="Old form SPEED@TO_DEG (the direction it blows to).")


def _runs(default):
    return opt.number_option(default, "--runs", "Seeded runs.", 1, MAX_RUNS)


def _particles():
    return opt.number_option(384, "--particles", "PSO swarm size.", 2, 100_000)


def _iterations():
    return opt.number_option(35, "--iterations", "PSO iterations per plan.", 0, 10_000)


def _airspeed_min():
    return opt.number_option(12.0, "--airspeed-min-mps", "Lowest airspeed, m/s.", 0.0, 100.0, open_low=True)


def _airspeed_max():
    return opt.number_option(22.0, "--airspeed-max-mps", "Highest airspeed, m/s.", 0.0, 100.0, open_low=True)


def _roll_max():
    return opt.number_option(45.0, "--roll-max-deg", "Largest roll angle, degrees.", 0.0, 89.0, open_low=True)


def _poc_model():
    return typer.Option("a19", "--poc-model", metavar="a19|iamsar",
                        help="POC map: a19 (the thesis fit) or iamsar (fig. A.1's normal).",
                        callback=lambda value: opt.choice("--poc-model", value, ("a19", "iamsar")))


def _wind(speed_mps: float, from_deg: float, legacy: Optional[str]):
    """The Wind of --wind-speed-mps/--wind-from-deg, or of the old --wind SPEED@TO_DEG."""
    from seacam.search.vehicle import Wind, parse_wind

    if legacy is None:
        return Wind.from_direction(speed_mps, from_deg)
    try:
        return parse_wind(legacy)
    except BadInputError as error:
        raise BadInputError("--wind", error.problem) from None


def _datum(text: Optional[str], why: str = "the mission files") -> tuple[float, float]:
    from seacam.search.export import parse_datum

    if text is None:
        raise BadInputError("--datum", f"required for {why}: LAT,LON in degrees (WGS84); there is no default")
    with _Flags():
        return parse_datum(text)


def _datum_option(help: str = "Datum LAT,LON, degrees (WGS84); required, no default."):
    return typer.Option(None, "--datum", metavar="LAT,LON", help=help)


def _flight_altitude(altitude_m: Optional[float]) -> float:
    """The altitude written into plans: always the operator's (the sweep width depends on it)."""
    if altitude_m is None:
        raise BadInputError("--altitude-m", "required for the plans: the flight altitude in metres above the "
                            "take-off point (the usual limit is 120 m); there is no default")
    return altitude_m


@dataclass(frozen=True)
class Flight:
    """The options ``simulate`` and ``compare`` share: the area, the wind, the swarm and
    the vehicle (as typed; checked by their ranges and by seacam.search.scenario)."""

    duration_min: float
    wind_speed_mps: float
    wind_from_deg: float
    wind: Optional[str]
    speed_mps: float
    endurance_min: Optional[float]
    search_endurance_min: Optional[float]
    sweep_width_m: Optional[float]
    cell_m: float
    particles: int
    iterations: int
    airspeed_min_mps: float
    airspeed_max_mps: float
    roll_max_deg: float
    target: str
    current_speed_mps: float
    current_to_deg: float
    diffusivity_m2ps: float
    drift_particles: int
    drift_netcdf: Optional[Path]
    drift_offset_min: float
    lookahead_s: float

    def planned(self, scenario):
        """``scenario`` with the planner's longer lookahead set to --lookahead-s."""
        return replace(scenario, planner=replace(scenario.planner, lookahead_s=float(self.lookahead_s)))

    def wind_value(self):
        return _wind(self.wind_speed_mps, self.wind_from_deg, self.wind)

    def limits(self):
        from seacam.search.vehicle import VehicleLimits

        with _Flags():
            return VehicleLimits(self.airspeed_min_mps, self.airspeed_max_mps, self.roll_max_deg)

    def drift(self, grid, side_m: float, datum, seed: int, poc_map=None):
        """(grid, Drift, datum): the target's drift over the mission (--target's leeway or
        the --drift-netcdf particles, whose grid is the square around the datum: --datum,
        else the particles' centre at launch)."""
        horizon = setup.poc_horizon_s(self.duration_min)
        opt.choice("--target", self.target, TARGETS)
        with _Flags():
            if self.drift_netcdf is None:
                return grid, setup.leeway_drift(grid, self.wind_value(), self.target, self.current_speed_mps,
                                                self.current_to_deg, self.diffusivity_m2ps, horizon,
                                                self.drift_particles, seed), datum
            if self.target != "fixed" or self.current_speed_mps > 0:
                raise BadInputError("--drift-netcdf", "the OpenDrift run is the drift: give it without --target "
                                                      "and --current-speed-mps")
            if poc_map is not None:
                raise BadInputError("--drift-netcdf", "the OpenDrift particles are the POC map: give it without "
                                                      "--poc-map")
            offset = self.drift_offset_min * 60.0
            if datum is None:
                datum = setup.opendrift_datum(self.drift_netcdf, offset)
            grid, drift = setup.opendrift_drift(self.drift_netcdf, datum, side_m, self.cell_m, offset, horizon)
            return grid, drift, datum

    def settings(self) -> dict:
        """The options as the run manifest keeps them (a resume must have the same)."""
        values = {flag: getattr(self, name) for name, flag in _FLIGHT_FLAGS.items()}
        values["--drift-netcdf"] = _file_identity(self.drift_netcdf, "--drift-netcdf")
        return values


_FLIGHT_OPTIONS = {
    "duration_min": _duration(), "wind_speed_mps": _wind_speed(), "wind_from_deg": _wind_from(),
    "wind": _legacy_wind(), "speed_mps": _speed(), "endurance_min": _endurance(),
    "search_endurance_min": _search_endurance(), "sweep_width_m": _sweep_width(), "cell_m": _cell(),
    "particles": _particles(), "iterations": _iterations(), "airspeed_min_mps": _airspeed_min(),
    "airspeed_max_mps": _airspeed_max(), "roll_max_deg": _roll_max(),
    "target": typer.Option("fixed", "--target", metavar="fixed|piw",
                           help="fixed: the POC map stays; piw: a person in the water drifting with the current "
                                "and the IAMSAR leeway of PIW-1 (0.96% of the wind downwind, +-0.54% crosswind, "
                                "with their scatter): the map moves and spreads."),
    "current_speed_mps": opt.number_option(0.0, "--current-speed-mps", "Surface current, m/s (with --target piw).",
                                           0.0, 10.0),
    "current_to_deg": opt.number_option(0.0, "--current-to-deg",
                                        "Where the current flows TO, degrees clockwise from north.", -360.0, 360.0),
    "diffusivity_m2ps": opt.number_option(0.0, "--diffusivity-m2ps",
                                          "Horizontal diffusivity K of the drift, m^2/s (a random walk; spread "
                                          "sqrt(2 K t); with --target piw).", 0.0, 1000.0),
    "drift_particles": opt.number_option(LEEWAY_PARTICLES, "--drift-particles",
                                         "Particles that stand for the drifting target (with --target piw).",
                                         2, MAX_PARTICLES),
    "drift_netcdf": typer.Option(None, "--drift-netcdf", metavar="FILE.nc", dir_okay=False,
                                 help="The particles of an OpenDrift Leeway run (its CF trajectory netCDF: lon, "
                                      "lat, time, status) as the drifting target and its POC map."),
    "drift_offset_min": opt.number_option(0.0, "--drift-offset-min",
                                          "Launch this many minutes after the start of the --drift-netcdf run.",
                                          0.0, 1_000_000.0),
    "lookahead_s": opt.number_option(120.0, "--lookahead-s",
                                     "MPC: seconds over which the swarm's plan is judged against the IAMSAR "
                                     "pattern's continuation before it is flown (docs/search.md, departure 8); "
                                     "0: the swarm's plan is always flown.", 0.0, 3600.0),
}
flight_options = opt.option_group("flight", Flight, _FLIGHT_OPTIONS)

#: The Flight fields a run's results depend on, and their flags (the run manifest's keys);
#: the --drift-netcdf file goes in by its content (Flight.settings)
_FLIGHT_FLAGS = {name: info.param_decls[0] for name, info in _FLIGHT_OPTIONS.items() if name != "drift_netcdf"}


def _file_identity(path: Optional[Path], flag: str):
    """A file the results depend on, as the manifest keeps it: its name and SHA-256."""
    if path is None:
        return None
    return {"name": Path(path).name, "sha256": file_sha256(path, flag)}


def _runs_table(out: Optional[Path], names: list[str], force: bool):
    """The runs table's folder: --out (checked; an earlier run there of this command is
    resumed, its files rewritten) or a temporary one. Yields (table path, resuming)."""
    import contextlib
    import tempfile

    from seacam.io.manifest import manifest_path

    @contextlib.contextmanager
    def folder():
        if out is None:
            with tempfile.TemporaryDirectory(prefix="seacam-runs-") as temporary:
                yield Path(temporary) / RUNS_TABLE, False
            return
        table = Path(out) / RUNS_TABLE
        resuming = not force and manifest_path(table).is_file()
        if not resuming:
            check_writable_folder(out, [*names, RUNS_TABLE], force)
        yield table, resuming

    return folder()


def _failed(batch) -> None:
    """A mission that failed (each is the same setup's failure): exit 2 naming the flag."""
    if not batch.failed:
        return
    text = batch.failed[0]["error"]
    field, _, problem = text.partition(": ")
    raise BadInputError(_FLAGS.get(field, field) if problem else "--runs", problem or text)



def _sweep(sweep_width_m, camera, altitude_m, sensor_radius_m=None, flight_altitude=False):
    """The Sweep of --sweep-width-m or of --camera at --altitude-m; with ``flight_altitude``
    --altitude-m may also stand alone (the altitude of the plans, W from --sweep-width-m)."""
    spec = None if camera is None else opt.load_camera_option(camera)
    if camera is not None and altitude_m is None:
        raise BadInputError("--altitude-m", "--camera needs the altitude of the camera")
    if camera is None and altitude_m is not None and not flight_altitude:
        raise BadInputError("--camera", "--altitude-m gives the sweep width only with --camera")
    if camera is None:
        altitude_m = None
    if camera is not None and sweep_width_m is not None:
        raise BadInputError("--sweep-width-m", "give either --sweep-width-m or --camera with --altitude-m")
    with _Flags():
        return setup.sweep(sweep_width_m, spec, altitude_m, sensor_radius_m)


def _area(speed_mps, sweep_, endurance_min, search_endurance_min, cell_m, poc_model, poc_map=None, facilities=1):
    """(grid, figures, datum of the map or None)."""
    from seacam.search.area import load_poc_map

    with _Flags():
        figures = setup.area_figures(speed_mps, sweep_.width_m, facilities, endurance_min, search_endurance_min)
        if poc_map is not None:
            grid, centre = load_poc_map(poc_map, cell_m)
            return grid, figures, centre
        return setup.area_grid(figures.side_m, cell_m, poc_model), figures, None


def _figures(figures) -> dict:
    return {"effort_m2": figures.effort_m2, "total_effort_m2": figures.total_effort_m2, "side_m": figures.side_m}


def _echo_json(obj) -> None:
    typer.echo(dumps_json(obj, indent=None))


def _progress():
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                    TimeRemainingColumn(), console=Console(stderr=True), transient=True)


# ------------------------------------------------------------------------- verbs
@app.command("area")
@opt.old_spellings(_OLD)
def area_cmd(
    speed_mps: float = _speed(),
    endurance_min: Optional[float] = _endurance(),
    search_endurance_min: Optional[float] = _search_endurance(),
    sweep_width_m: Optional[float] = _sweep_width(),
    camera: Optional[str] = opt.camera_option(False, "Camera (name or TOML): W = its nadir across-track footprint."),
    altitude_m: Optional[float] = _camera_altitude(),
    facilities: int = opt.number_option(1, "--facilities", "Number of identical facilities.", 1, 1000),
    cell_m: float = _cell(),
    poc_model: str = _poc_model(),
    out: Optional[Path] = opt.out_dir_option("Folder for poc.csv and poc.png."),
    force: bool = opt.force_option(),
    as_json: bool = opt.json_option(),
) -> None:
    """IAMSAR search effort, square area and POC grid of a single-point datum (A.3, A.7)."""
    sweep_ = _sweep(sweep_width_m, camera, altitude_m)
    grid, figures, _ = _area(speed_mps, sweep_, endurance_min, search_endurance_min, cell_m, poc_model,
                             facilities=facilities)
    report = {"sweep_width_m": sweep_.width_m, "sensor_radius_m": sweep_.sensor_radius_m, **_figures(figures),
              "area_km2": figures.total_effort_m2 / 1e6, "cells": list(grid.shape),
              "cell_m": grid.cell_m, "poc_peak": float(grid.rewards.max()), "files": []}
    if out is not None:
        from seacam.search.export import write_text
        from seacam.search.plots import map_figure, save_figure

        check_writable_folder(out, ("poc.csv", "poc.png"), force)
        rows = "\n".join(",".join(f"{v:.8g}" for v in row) for row in grid.rewards[::-1])
        report["files"].append(str(write_text(out / "poc.csv", rows + "\n", force)))
        report["files"].append(str(save_figure(map_figure(grid, title="POC map"), out / "poc.png", force)))
    if as_json:
        _echo_json(report)
        return
    width, radius = sweep_.width_m, sweep_.sensor_radius_m
    typer.echo(f"sweep width      {width:.1f} m (sensor radius {radius:.1f} m)")
    typer.echo(f"search endurance {figures.search_endurance_min:.1f} min")
    typer.echo(f"search effort    {figures.effort_m2 / 1e6:.2f} km^2 per facility, "
               f"{figures.total_effort_m2 / 1e6:.2f} km^2 in total")
    typer.echo(f"search area      {figures.side_m / 1000:.2f} km x {figures.side_m / 1000:.2f} km")
    typer.echo(f"grid             {grid.shape[0]} x {grid.shape[1]} cells of {grid.cell_m:g} m, "
               f"peak POC {grid.rewards.max() * 100:.3f}%")
    for path in report["files"]:
        typer.echo(f"wrote {path}")


def _sweep_source(sweep_width_m, camera, altitude_m) -> str:
    """Where the sweep width came from, for every figure printed."""
    if camera is not None:
        return f"--camera {camera} at --altitude-m {altitude_m:g}"
    if sweep_width_m is not None:
        return "--sweep-width-m"
    return (f"default: the thesis's IR camera at {setup.DEFAULT_SWEEP_ALTITUDE_M:.0f} m; "
            "give --camera for another altitude")


def _plan_routes(kind, uavs, spacing_m, side_m, first_course_deg, radius_m=None):
    from seacam.search.patterns import split_pattern

    with _Flags():
        return split_pattern(kind, uavs, spacing_m, side_m, math.radians(first_course_deg), radius_m)


def _check_endurance(routes, homes, speed_mps, endurance_min, allow_long) -> list:
    """Route lengths (m); refuse (exit 2) a route longer than the endurance unless
    ``allow_long``, then warn on stderr with its length."""
    lengths, too_long = route_lengths_over_endurance(routes, homes, speed_mps, endurance_min)
    for text in too_long:
        if not allow_long:
            raise BadInputError("--endurance-min", text + " (more --uavs, a wider --spacing-m, a smaller "
                                "--side-m, or --allow-over-endurance)")
        typer.echo(f"warning: {text}", err=True)
    return lengths


def _plan_names(uavs: int) -> list[str]:
    return [f"uav{k}.plan" for k in range(uavs)] + ["plans.kml", "plans.geojson"]


def _echo_used(datum_text, altitude_m, sweep_text, width_m) -> None:
    typer.echo(f"datum {datum_text}; altitude {altitude_m:g} m above take-off (--altitude-m); "
               f"sweep width {width_m:.0f} m ({sweep_text})")


@app.command("pattern")
@opt.old_spellings(_OLD)
def pattern_cmd(
    kind: Optional[str] = typer.Option(None, "--kind", metavar="|".join(PATTERNS),
                                       help="The pattern: expanding-square, sector or parallel."),
    kind_positional: Optional[str] = typer.Argument(None, hidden=True, help="Old form of --kind."),
    datum: Optional[str] = _datum_option(),
    spacing_m: Optional[float] = opt.number_option(None, "--spacing-m", "Track spacing S, m (default: sweep width).",
                                                   0.0, MAX_SIDE_M, open_low=True),
    sweep_width_m: Optional[float] = _sweep_width(),
    camera: Optional[str] = opt.camera_option(False, "Camera (name or TOML) for W, at --altitude-m."),
    side_m: float = opt.number_option(4800.0, "--side-m", "Side of the square area, m.", 0.0, MAX_SIDE_M,
                                      open_low=True),
    radius_m: Optional[float] = opt.number_option(None, "--radius-m", "Sector radius, m (default side / 2).",
                                                  0.0, MAX_SIDE_M, open_low=True),
    first_course_deg: float = opt.number_option(0.0, "--first-course-deg",
                                                "Course of the first leg, degrees clockwise from north.",
                                                -360.0, 360.0),
    altitude_m: Optional[float] = _camera_altitude(
        None, "Flight altitude, metres above the take-off point (the plan's relative frame; at sea "
              "about mean sea level), required; also the camera's for --camera."),
    speed_mps: float = opt.number_option(16.0, "--speed-mps", "Cruise speed for the plan, m/s.", 0.0, 100.0,
                                         open_low=True),
    out: Path = opt.out_option("Mission file: .plan (QGroundControl) or .geojson.", required=True),
    force: bool = opt.force_option(),
    as_json: bool = opt.json_option(),
) -> None:
    """A standard search pattern around a datum, as a QGroundControl mission or GeoJSON."""
    from seacam.geometry import LocalFrame
    from seacam.search.export import qgc_plan, waypoints_geojson, write_json

    from seacam.io.atomic import check_writable

    kind = opt.choice("--kind", opt.alias(kind, kind_positional, "--kind", "KIND (positional)", required=True),
                      PATTERNS)
    suffix = out.suffix.lower()
    if suffix not in (".plan", ".geojson", ".json"):
        raise BadInputError("--out", f"must end in .plan or .geojson, got {out.name}")
    check_writable(out, force, "--out")
    if camera is not None:  # the camera's sweep width needs its altitude first
        _flight_altitude(altitude_m)
    width = _sweep(sweep_width_m, camera, altitude_m, flight_altitude=True).width_m
    track = width if spacing_m is None else spacing_m
    waypoints = _plan_routes(kind, 1, track, side_m, first_course_deg, radius_m)[0]
    lat, lon = _datum(datum, "the mission file")
    altitude = _flight_altitude(altitude_m)
    frame = LocalFrame(lat, lon)
    fence = np.array([[-1, -1], [-1, 1], [1, 1], [1, -1], [-1, -1]]) * side_m / 2.0
    with _Flags():
        if suffix == ".plan":
            document = qgc_plan(frame, waypoints, altitude, speed_mps, fence_ne=fence)
        else:
            document = waypoints_geojson(frame, waypoints, altitude, kind)
    write_json(out, document, force)
    length = float(np.sum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1)))
    if kind == "sector":
        track = None
    report = {"pattern": kind, "waypoints": len(waypoints), "track_spacing_m": track,
              "route_km": length / 1000, "flight_min_at_speed": length / speed_mps / 60, "file": str(out),
              "datum_deg": [lat, lon], "altitude_m": altitude, "sweep_width_m": width,
              "sweep_width_from": _sweep_source(sweep_width_m, camera, altitude)}
    if as_json:
        _echo_json(report)
        return
    _echo_used(f"{lat:.5f},{lon:.5f} (--datum)", altitude, report["sweep_width_from"], width)
    spacing_text = "legs of the sector radius" if track is None else f"track spacing {track:.0f} m"
    typer.echo(f"{kind}: {len(waypoints)} waypoints, {spacing_text}, "
               f"route {length / 1000:.1f} km ({length / speed_mps / 60:.0f} min at {speed_mps:g} m/s)")
    typer.echo(f"wrote {out}")


@app.command("plan")
@opt.old_spellings(_OLD)
@flight_options
def plan_cmd(
    kind: str = typer.Option(..., "--kind", metavar="|".join(PATTERNS) + "|mpc",
                             help="IAMSAR pattern split over --uavs, or mpc: one seeded MPC mission's paths."),
    uavs: int = opt.number_option(1, "--uavs", "Number of UAVs (one .plan each).", 1, 16),
    flight: Flight = None,
    datum: Optional[str] = _datum_option(),
    altitude_m: Optional[float] = _camera_altitude(
        None, "Flight altitude, metres above the take-off point (the plans' relative frame), required; "
              "also the camera's for --camera."),
    camera: Optional[str] = opt.camera_option(False, "Camera (name or TOML) for W and R_e, at --altitude-m."),
    spacing_m: Optional[float] = opt.number_option(None, "--spacing-m",
                                                   "Track spacing S of the whole pattern, m (default: sweep width).",
                                                   0.0, MAX_SIDE_M, open_low=True),
    side_m: Optional[float] = opt.number_option(None, "--side-m",
                                                "Side of the square area, m (default: the IAMSAR area).",
                                                0.0, MAX_SIDE_M, open_low=True),
    first_course_deg: float = opt.number_option(0.0, "--first-course-deg",
                                                "Course of the first leg, degrees clockwise from north.",
                                                -360.0, 360.0),
    allow_long: bool = typer.Option(False, "--allow-over-endurance",
                                    help="Write a route longer than --endurance-min, with a warning."),
    tolerance_m: float = opt.number_option(PLAN_TOLERANCE_M, "--tolerance-m",
                                           "mpc: waypoints keep the flown path within this distance, m.",
                                           0.0, 10_000.0, open_low=True),
    seed: int = opt.seed_option(),
    out: Path = opt.out_dir_option("Folder for uav<k>.plan (QGroundControl), plans.kml, plans.geojson.",
                                   required=True),
    force: bool = opt.force_option(),
    as_json: bool = opt.json_option(),
) -> None:
    """Mission files for every UAV without a Monte-Carlo: a split IAMSAR pattern or the MPC."""
    from seacam.geometry import LocalFrame

    kind = opt.choice("--kind", kind, (*PATTERNS, "mpc"))
    lat, lon = _datum(datum)
    altitude = _flight_altitude(altitude_m)
    sweep_ = _sweep(flight.sweep_width_m, camera, altitude, flight_altitude=True)
    grid, figures, _ = _area(flight.speed_mps, sweep_, flight.endurance_min, flight.search_endurance_min,
                             flight.cell_m, "a19", facilities=uavs)
    side = figures.side_m if side_m is None else side_m
    fence = np.array([[-1, -1], [-1, 1], [1, 1], [1, -1], [-1, -1]]) * side / 2.0
    check_writable_folder(out, _plan_names(uavs), force)
    if kind == "mpc":
        routes, homes = _mpc_routes(grid, sweep_, flight, uavs, seed, tolerance_m, figures.side_m, (lat, lon))
        fence = grid.corners_ne()
    else:
        routes = _plan_routes(kind, uavs, sweep_.width_m if spacing_m is None else spacing_m, side,
                              first_course_deg)
        homes = None
    lengths = _check_endurance(routes, homes, flight.speed_mps, flight.endurance_min, allow_long)
    with _Flags():
        files = write_plans(out, LocalFrame(lat, lon), routes, homes, altitude, flight.speed_mps, fence, kind,
                             force)
    report = {"kind": kind, "uavs": uavs, "datum_deg": [lat, lon], "altitude_m": altitude,
              "sweep_width_m": sweep_.width_m, "sweep_width_from": _sweep_source(flight.sweep_width_m, camera, altitude),
              "side_m": side, "waypoints": [len(r) for r in routes], "route_km": [x / 1000 for x in lengths],
              "flight_min": [x / flight.speed_mps / 60 for x in lengths], "endurance_min": flight.endurance_min,
              "files": files}
    if as_json:
        _echo_json(report)
        return
    _echo_used(f"{lat:.5f},{lon:.5f} (--datum)", altitude, report["sweep_width_from"], sweep_.width_m)
    for k, (route, length) in enumerate(zip(routes, lengths)):
        typer.echo(f"UAV {k}: {kind}, {len(route)} waypoints, route {length / 1000:.1f} km "
                   f"({length / flight.speed_mps / 60:.1f} min at {flight.speed_mps:g} m/s)")
    if flight.endurance_min is None:
        typer.echo("endurance not checked (no --endurance-min)")
    for path in files:
        typer.echo(f"wrote {path}")


def _mpc_routes(grid, sweep_, flight, uavs, seed, tolerance_m, side_m, datum):
    """Waypoints (from the first reward on) and homes (the loiter exits) of one seeded MPC mission."""
    from seacam.search.experiment import run_mpc
    from seacam.search.pso import PSOConfig

    grid, drift, _ = flight.drift(grid, side_m, datum, seed)
    with _Flags():
        scenario = setup.scenario(grid, sweep_, flight.wind_value(), uavs, flight.duration_min,
                                  PSOConfig(particles=flight.particles, iterations=flight.iterations),
                                  flight.limits(), drift_ne=drift.drift_ne, target=drift.particles)
        scenario = flight.planned(scenario)
        result = run_mpc(scenario, uavs, 1, seed)[0]
    return track_routes(result, tolerance_m)


@app.command("simulate")
@opt.old_spellings(_OLD)
@flight_options
def simulate_cmd(
    uavs: int = opt.number_option(3, "--uavs", "Number of UAVs.", 1, 16),
    flight: Flight = None,
    runs: int = _runs(1),
    seed: int = opt.seed_option(),
    out: Optional[Path] = opt.out_dir_option("Folder for pos.csv, pos.png, map.png, mission.geojson, summary.json."),
    datum: Optional[str] = _datum_option("Datum LAT,LON, degrees (WGS84), for the files of --out; no default "
                                         "(a GeoTIFF --poc-map brings its centre)."),
    animate: Optional[str] = typer.Option(None, "--animate", metavar="gif|html",
                                          help="Also write mission.gif or mission.html."),
    camera: Optional[str] = opt.camera_option(False, "Camera (name or TOML) for W and R_e, at --altitude-m."),
    altitude_m: Optional[float] = _camera_altitude(
        None, "Flight altitude, metres above the take-off point, for the plans of --out (required with "
              "--out); also the camera's for --camera."),
    sensor_radius_m: Optional[float] = opt.number_option(None, "--sensor-radius-m",
                                                         "Sensor radius R_e, m (default W/2 or from the camera).",
                                                         0.0, 100_000.0, open_low=True),
    poc_model: str = _poc_model(),
    poc_map: Optional[Path] = typer.Option(None, "--poc-map", metavar="FILE",
                                           help="User POC map (.csv with --cell-m, or a GeoTIFF in metres)."),
    time_budget_ms: Optional[float] = opt.number_option(None, "--time-budget-ms",
                                                        "Time-bounded PSO instead of fixed iterations, ms.",
                                                        0.0, 60_000.0, open_low=True),
    separation_m: float = opt.number_option(100.0, "--separation-m", "Separation r_c between UAVs, m.",
                                            0.0, 10_000.0),
    delay_s: float = opt.number_option(0.4, "--delay-s", "Solve + message delay compensated, s.", 0.0, 0.99),
    workers: Optional[int] = opt.workers_option("runs"),
    scheduler: Optional[str] = opt.scheduler_option("runs"),
    force: bool = opt.force_option(),
    as_json: bool = opt.json_option(),
) -> None:
    """Fly MPC-planned UAVs over the POC grid (progress bar); POS curve, map, GeoJSON.
    With --out, each run is journaled as it finishes: rerun the same command to resume."""
    from seacam.search.experiment import summarise
    from seacam.search.pso import PSOConfig

    duration_min = flight.duration_min
    sweep_ = _sweep(flight.sweep_width_m, camera, altitude_m, sensor_radius_m, flight_altitude=True)
    grid, figures, centre = _area(flight.speed_mps, sweep_, flight.endurance_min, flight.search_endurance_min,
                                  flight.cell_m, poc_model, poc_map)
    lat_lon = None if datum is None else _datum(datum)
    if centre is not None:
        lat_lon = centre
    grid, drift, lat_lon = flight.drift(grid, figures.side_m, lat_lon, seed, poc_map)
    with _Flags():
        budget = None if time_budget_ms is None else time_budget_ms / 1000.0
        scenario = setup.scenario(grid, sweep_, flight.wind_value(), uavs, duration_min,
                                  PSOConfig(particles=flight.particles, iterations=flight.iterations,
                                            time_budget_s=budget),
                                  flight.limits(), separation_m, delay_s, drift.drift_ne, drift.particles)
        scenario = flight.planned(scenario)
    if centre is not None:
        lat, lon, datum_from = *centre, "the --poc-map GeoTIFF's centre"
    elif datum is not None:
        lat, lon, datum_from = *lat_lon, "--datum"
    elif lat_lon is not None:
        lat, lon, datum_from = *lat_lon, "the --drift-netcdf particles' centre at launch"
    else:
        lat = lon = datum_from = None
    geographic = lat is not None and altitude_m is not None  # no silent datum or altitude
    names = ["pos.csv", "pos.png", "map.png", "summary.json"]
    names += ["mission.geojson"] if lat is not None else []
    names += _plan_names(uavs) if geographic else []
    if animate is not None:
        names.append(f"mission.{opt.choice('--animate', animate, ('gif', 'html'))}")
    settings = {**flight.settings(), "--uavs": uavs, "--seed": seed, "--camera": camera, "--altitude-m": altitude_m,
                "--sensor-radius-m": sensor_radius_m, "--poc-model": poc_model,
                "--poc-map": _file_identity(poc_map, "--poc-map"), "--time-budget-ms": time_budget_ms,
                "--separation-m": separation_m, "--delay-s": delay_s, "--datum": datum}
    in_process = workers is None and scheduler is None
    options = opt.batch_options(workers, scheduler, force, "search runs", progress=not in_process)
    with _runs_table(out, names, force) as (table, resuming), _Flags(), opt.interruption_reported(), \
            (_progress() if in_process else contextlib.nullcontext()) as bar:
        task = None if bar is None else bar.add_task(f"{uavs} UAV(s), {runs} run(s)", total=1.0)
        progress = None if bar is None else (lambda run, d, t: bar.update(task, completed=(run.k + d / t) / runs))
        curves, batch = run_missions(scenario, mpc_runs([uavs], runs, seed, tracks_of_first=True), duration_min,
                                     table, Manifest("search simulate", settings), options, progress)
    _failed(batch)
    force = force or resuming  # the files of the run resumed are its own
    results = curves[f"MPC x{uavs}"]
    label = f"MPC x{uavs}"
    summary = {"uavs": uavs, "grid": list(grid.shape), **_figures(figures),
               **summarise(results, 0.5, duration_min), "sweep_width_m": sweep_.width_m,
               "sweep_width_from": _sweep_source(flight.sweep_width_m, camera, altitude_m),
               "altitude_m": altitude_m, "datum_deg": None if lat is None else [lat, lon], "datum_from": datum_from,
               "target": flight.target, "drift": drift.source, "drift_ne_mps": list(scenario.drift_ne),
               "runs_resumed": batch.resumed}
    summary["files"] = [] if out is None else [str(table)]
    if out is not None and not geographic:
        typer.echo("note: no plans were written (and no mission.geojson without --datum): they need --datum "
                   "and --altitude-m (there are no defaults)", err=True)
    if out is not None and geographic:
        from seacam.geometry import LocalFrame

        routes, homes = track_routes(results[0], PLAN_TOLERANCE_M)
        _check_endurance(routes, homes, flight.speed_mps, flight.endurance_min, allow_long=True)
        with _Flags():
            plans = write_plans(out, LocalFrame(lat, lon), routes, homes, altitude_m, flight.speed_mps,
                                 grid.corners_ne(), label, force)
        summary["files"] += plans
    if out is not None:
        summary["files"] += _write_outputs(out, grid, {label: results}, results[0], duration_min,
                                           lat, lon, animate, force, summary)
    if as_json:
        _echo_json(summary)
        return
    if lat is not None:
        typer.echo(f"datum {lat:.5f},{lon:.5f} ({datum_from})")
    altitude_text = "" if altitude_m is None else f"altitude {altitude_m:g} m above take-off (--altitude-m); "
    typer.echo(f"{altitude_text}sweep width {sweep_.width_m:.0f} m ({summary['sweep_width_from']}), "
               f"sensor radius {sweep_.sensor_radius_m:.0f} m")
    if drift.particles is not None:
        typer.echo(f"target: {drift.source}, drifting {math.hypot(*scenario.drift_ne):.3f} m/s to "
                   f"{math.degrees(math.atan2(scenario.drift_ne[1], scenario.drift_ne[0])) % 360:.0f} deg on "
                   f"average; {drift.particles.weights.size} particles: the map moves and spreads, the planner "
                   "and the POS follow it")
    if batch.resumed:
        typer.echo(f"resumed {batch.resumed} of {runs} run(s) from {table}")
    _print_summary({label: summary}, duration_min)
    for path in summary["files"]:
        typer.echo(f"wrote {path}")


def _write_outputs(out, grid, curves, first, minutes, lat, lon, animate, force, summary):
    from seacam.geometry import LocalFrame
    from seacam.search.export import mission_geojson, pos_table_csv, write_json, write_text
    from seacam.search.plots import animation_bytes, map_figure, pos_figure, save_figure

    files = [write_text(out / "pos.csv", pos_table_csv(curves, minutes), force),
             save_figure(pos_figure(curves, minutes), out / "pos.png", force),
             save_figure(map_figure(grid, first, title=f"{first.label}, first run"), out / "map.png", force)]
    if lat is not None:
        files.append(write_json(out / "mission.geojson", mission_geojson(LocalFrame(lat, lon), grid, [first]),
                                force))
    if animate is not None:
        files.append(animation_bytes(grid, first, out / f"mission.{animate}", force))
    files.append(out / "summary.json")
    summary = dict(summary, files=summary["files"] + [str(f) for f in files])
    write_json(out / "summary.json", summary, force)
    return [str(f) for f in files]


def _print_summary(rows: dict, minutes: float) -> None:
    typer.echo(f"{'profile':<28} {'runs':>4} {'t(50% POS) min':>15} {f'POS @ {minutes:g} min':>13}"
               f" {'airspeed m/s':>12}")
    for label, s in rows.items():
        t50 = s.get("minutes_to_50pct")
        t50_text = f"{t50:15.2f}" if t50 is not None and math.isfinite(t50) else f"{'not reached':>15}"
        typer.echo(f"{label:<28} {s['runs']:>4} {t50_text} {s[f'pos_at_{minutes:g}min']:>13.3f}"
                   f" {s['mean_airspeed_mps']:>12.1f}")


def _counts(text: str) -> list[int]:
    try:
        counts = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise BadInputError("--uavs", f"must be comma-separated integers, got {text!r}") from None
    if not counts:
        raise BadInputError("--uavs", "needs at least one UAV count")
    for count in counts:
        opt.check_number("--uavs", count, 1, 16)
    return counts


@app.command("compare")
@opt.old_spellings(_OLD)
@flight_options
def compare_cmd(
    uavs: str = typer.Option("1,2,3", "--uavs", metavar="N,N,...", help="Comma-separated UAV counts, each 1..16."),
    baseline: str = typer.Option("expanding-square", "--baseline", metavar="KIND,...",
                                 help="Comma-separated patterns: expanding-square, sector, parallel."),
    runs: int = _runs(5),
    flight: Flight = None,
    seed: int = opt.seed_option(),
    spacing_m: Optional[float] = opt.number_option(None, "--spacing-m",
                                                   "Pattern track spacing, m (default: sweep width).",
                                                   0.0, MAX_SIDE_M, open_low=True),
    pattern_airspeed_mps: Optional[float] = opt.number_option(None, "--pattern-airspeed-mps",
                                                              "Pattern airspeed, m/s (default: the MPC's mean).",
                                                              0.0, 100.0, open_low=True),
    out: Optional[Path] = opt.out_dir_option("Folder for compare.csv, pos.png, summary.json and runs.csv (the "
                                             "runs' journal: rerun the same command to resume)."),
    workers: Optional[int] = opt.workers_option("runs"),
    scheduler: Optional[str] = opt.scheduler_option("runs"),
    force: bool = opt.force_option(),
    as_json: bool = opt.json_option(),
) -> None:
    """Time to 50% POS and POS at --duration-min for MPC with each UAV count and the baselines.
    Each Monte-Carlo run is an item of the batch runner: --workers/--scheduler fly them on Dask."""
    from seacam.io import csv_text
    from seacam.search.experiment import run_pattern, summarise
    from seacam.search.pso import PSOConfig

    duration_min = flight.duration_min
    counts = _counts(uavs)
    kinds = [opt.choice("--baseline", k.strip(), PATTERNS) for k in baseline.split(",") if k.strip()]
    sweep_ = _sweep(flight.sweep_width_m, None, None)
    grid, _, _ = _area(flight.speed_mps, sweep_, flight.endurance_min, flight.search_endurance_min,
                       flight.cell_m, "a19")
    grid, drift, _ = flight.drift(grid, grid.size_m[0], None, seed)
    with _Flags():
        scenario = setup.scenario(grid, sweep_, flight.wind_value(), max(counts), duration_min,
                                  PSOConfig(particles=flight.particles, iterations=flight.iterations),
                                  flight.limits(), drift_ne=drift.drift_ne, target=drift.particles)
        scenario = flight.planned(scenario)
    settings = {**flight.settings(), "--seed": seed}
    in_process = workers is None and scheduler is None
    options = opt.batch_options(workers, scheduler, force, "search runs", progress=not in_process)
    planned = mpc_runs(counts, runs, seed)
    base = dict(zip((r.name for r in planned), np.cumsum([0] + [r.uavs for r in planned])[:-1]))
    rows = {}
    with _runs_table(out, ["compare.csv", "pos.png", "summary.json"], force) as (runs_table, resuming), _Flags(), \
            opt.interruption_reported(), (_progress() if in_process else contextlib.nullcontext()) as bar:
        task = None if bar is None else bar.add_task("MPC missions", total=sum(counts) * runs)
        progress = None if bar is None else (lambda run, d, t: bar.update(task, completed=base[run.name]
                                                                              + run.uavs * d / t))
        curves, batch = run_missions(scenario, planned, duration_min, runs_table, Manifest("search compare", settings),
                                     options, progress)
    _failed(batch)
    force = force or resuming  # the files of the run resumed are its own
    for n in counts:
        rows[f"MPC x{n}"] = summarise(curves[f"MPC x{n}"], 0.5, duration_min)
    airspeed = pattern_airspeed_mps
    if airspeed is None:
        airspeed = rows[f"MPC x{min(counts)}"]["mean_airspeed_mps"]
    with _Flags():
        for kind in kinds:
            result = run_pattern(scenario, kind, airspeed, spacing_m)
            curves[result.label] = [result]
            rows[result.label] = summarise([result], 0.5, duration_min)
    base = rows.get("MPC x1", {}).get("minutes_to_50pct")
    for label, row in rows.items():
        t50 = row["minutes_to_50pct"]
        row["speedup_vs_1uav_at_50pct"] = (base / t50 if base and t50 and math.isfinite(base)
                                           and math.isfinite(t50) else None)
    files = []
    if out is not None:
        from seacam.search.export import write_json, write_text
        from seacam.search.plots import pos_figure, save_figure

        header = ["profile", "runs", "minutes_to_50pct", "pos_at_min", "mean_airspeed_mps", "speedup_vs_1uav"]
        table = [[label, row["runs"], row["minutes_to_50pct"], row[f"pos_at_{duration_min:g}min"],
                  row["mean_airspeed_mps"], _float(row["speedup_vs_1uav_at_50pct"])] for label, row in rows.items()]
        files.append(str(write_text(out / "compare.csv", csv_text(header, table), force)))
        files.append(str(save_figure(pos_figure(curves, duration_min), out / "pos.png", force)))
        files += [str(out / "summary.json"), str(runs_table)]
        write_json(out / "summary.json", {"profiles": rows, "files": files, "drift": drift.source}, force)
    if as_json:
        _echo_json({"profiles": rows, "pattern_airspeed_mps": airspeed, "files": files, "drift": drift.source,
                    "runs_resumed": batch.resumed})
        return
    if batch.resumed:
        typer.echo(f"resumed {batch.resumed} of {len(planned)} run(s) from {runs_table}")
    _print_summary(rows, duration_min)
    for label, row in rows.items():
        if row["speedup_vs_1uav_at_50pct"] is not None and label != "MPC x1":
            typer.echo(f"speed-up of {label} over MPC x1 at 50% POS: {row['speedup_vs_1uav_at_50pct']:.2f}")
    for path in files:
        typer.echo(f"wrote {path}")


def _float(value) -> float:
    return float("nan") if value is None else float(value)
