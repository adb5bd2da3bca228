"""``seacam search``: IAMSAR area, search patterns as missions, simulated MPC searches and
their comparison with the patterns (thesis appendix A)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import typer

from seacam.errors import BadInputError

app = typer.Typer(help="Cooperative multi-UAV search planning by MPC (appendix A).",
                  no_args_is_help=True)

DEFAULT_DATUM = "63.70,9.00"  # open sea off Trondelag, Norway (for maps and missions)


def _clean(obj):
    """JSON-safe copy: NaN and infinities become null."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def _echo_json(obj) -> None:
    typer.echo(json.dumps(_clean(obj), allow_nan=False))


def _sweep(sweep_width: float | None, camera: str | None, altitude: float | None,
           sensor_radius: float | None) -> tuple[float, float]:
    """(sweep width W, sensor radius R_e) from --sweep-width or --camera/--altitude."""
    from seacam.search.area import sweep_width_from_camera

    if camera is not None or altitude is not None:
        if sweep_width is not None:
            raise BadInputError("sweep_width", "give either --sweep-width or --camera/--altitude")
        if camera is None or altitude is None:
            raise BadInputError("camera", "--camera and --altitude go together")
        width, radius = sweep_width_from_camera(camera, altitude)
    else:
        width = 400.0 if sweep_width is None else sweep_width
        if not width > 0:
            raise BadInputError("sweep_width", f"must be > 0, got {width:g}")
        radius = width / 2.0
    if sensor_radius is not None:
        if not sensor_radius > 0:
            raise BadInputError("sensor_radius", f"must be > 0, got {sensor_radius:g}")
        radius = sensor_radius
    return width, radius


THESIS_SEARCH_ENDURANCE_MIN = 60.0  # A.7.2: T = 60 min for the X8


def _grid(speed, endurance_min, sweep_width, facilities, cell, poc_model, poc_map,
          search_endurance_min=None):
    """Grid and effort figures. T = 85% of ``endurance_min`` (on-scene endurance) if given,
    else ``search_endurance_min``, else the thesis's 60 min (A.7.2)."""
    from seacam.search.area import (load_poc_map, search_effort_m2, square_grid, square_side_m,
                                    total_effort_m2)

    if endurance_min is not None and search_endurance_min is not None:
        raise BadInputError("endurance_min", "give --endurance-min or --search-endurance-min, not both")
    if endurance_min is not None:
        effort = search_effort_m2(speed, endurance_min * 60.0, sweep_width)
    else:
        minutes = THESIS_SEARCH_ENDURANCE_MIN if search_endurance_min is None else search_endurance_min
        effort = search_effort_m2(speed, minutes * 60.0, sweep_width, fraction=1.0)
    if int(facilities) < 1:
        raise BadInputError("facilities", f"must be >= 1, got {facilities}")
    total = total_effort_m2([effort] * int(facilities))
    side = square_side_m(total)
    if poc_map is not None:
        grid, centre = load_poc_map(poc_map, cell)
    else:
        grid, centre = square_grid(side, cell, poc_model), None
    return grid, {"effort_m2": effort, "total_effort_m2": total, "side_m": side}, centre


def _scenario(grid, sweep_width, radius, wind, uavs, minutes, particles, iterations,
              time_budget_ms, airspeed_min, airspeed_max, roll_max, separation, delay):
    from seacam.search.experiment import Scenario
    from seacam.search.mission import MissionConfig, PlannerConfig
    from seacam.search.pso import PSOConfig
    from seacam.search.vehicle import VehicleLimits, parse_wind

    limits = VehicleLimits(airspeed_min, airspeed_max, roll_max)
    budget = None if time_budget_ms is None else time_budget_ms / 1000.0
    if budget is not None and not budget > 0:
        raise BadInputError("time_budget_ms", f"must be > 0, got {time_budget_ms}")
    pso = PSOConfig(particles=particles, iterations=iterations, time_budget_s=budget)
    planner = PlannerConfig(sensor_radius_m=radius, separation_m=separation, pso=pso,
                            limits=limits)
    if radius <= grid.cell_m / math.sqrt(2.0):
        raise BadInputError("sensor_radius", f"{radius:g} m cannot cover a {grid.cell_m:g} m cell "
                            f"(needs > cell / sqrt 2 = {grid.cell_m / math.sqrt(2):.1f} m)")
    mission = MissionConfig(n_uavs=uavs, minutes=minutes, wind=parse_wind(wind), delay_s=delay)
    limits.check_wind(mission.wind)
    return Scenario(grid, planner, mission, sweep_width)


def _progress():
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                    TimeRemainingColumn(), console=Console(stderr=True), transient=True)


@app.command("area")
def area_cmd(
    speed: float = typer.Option(16.0, "--speed", help="Search speed V, m/s."),
    endurance_min: float = typer.Option(None, "--endurance-min", help="On-scene endurance, min (85% is searched)."),
    search_endurance_min: float = typer.Option(None, "--search-endurance-min",
                                               help="Search endurance T, min (default 60, thesis A.7.2)."),
    sweep_width: float = typer.Option(None, "--sweep-width", help="Sweep width W, m (default 400)."),
    camera: str = typer.Option(None, "--camera", help="Camera name or TOML: W = nadir across-track footprint."),
    altitude: float = typer.Option(None, "--altitude", help="Search altitude for --camera, m."),
    facilities: int = typer.Option(1, "--facilities", help="Number of identical facilities."),
    cell: float = typer.Option(100.0, "--cell", help="Cell width r_e, m."),
    poc_model: str = typer.Option("a19", "--poc-model", help="a19 (thesis fit) or iamsar (fig. A.1 normal)."),
    out: Path = typer.Option(None, "--out", help="Folder for poc.csv and poc.png."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
    as_json: bool = typer.Option(False, "--json", help="Machine-readable output."),
) -> None:
    """IAMSAR search effort, square area and POC grid of a single-point datum (A.3, A.7)."""
    width, radius = _sweep(sweep_width, camera, altitude, None)
    grid, figures, _ = _grid(speed, endurance_min, width, facilities, cell, poc_model, None,
                             search_endurance_min)
    report = {"sweep_width_m": width, "sensor_radius_m": radius, **figures,
              "area_km2": figures["total_effort_m2"] / 1e6, "cells": list(grid.shape),
              "cell_m": grid.cell_m, "poc_peak": float(grid.rewards.max()), "files": []}
    if out is not None:
        from seacam.search.export import check_writable, write_text
        from seacam.search.plots import map_figure, save_figure

        for name in ("poc.csv", "poc.png"):
            check_writable(out / name, force)
        rows = "\n".join(",".join(f"{v:.8g}" for v in row) for row in grid.rewards[::-1])
        report["files"].append(str(write_text(out / "poc.csv", rows + "\n", force)))
        report["files"].append(str(save_figure(map_figure(grid, title="POC map"), out / "poc.png", force)))
    if as_json:
        _echo_json(report)
        return
    typer.echo(f"sweep width      {width:.1f} m (sensor radius {radius:.1f} m)")
    typer.echo(f"search endurance {figures['effort_m2'] / (speed * width) / 60:.1f} min")
    typer.echo(f"search effort    {figures['effort_m2'] / 1e6:.2f} km^2 per facility, "
               f"{figures['total_effort_m2'] / 1e6:.2f} km^2 in total")
    typer.echo(f"search area      {figures['side_m'] / 1000:.2f} km x {figures['side_m'] / 1000:.2f} km")
    typer.echo(f"grid             {grid.shape[0]} x {grid.shape[1]} cells of {grid.cell_m:g} m, "
               f"peak POC {grid.rewards.max() * 100:.3f}%")
    for path in report["files"]:
        typer.echo(f"wrote {path}")


@app.command("pattern")
def pattern_cmd(
    kind: str = typer.Argument(..., help="expanding-square, sector or parallel."),
    datum: str = typer.Option(DEFAULT_DATUM, "--datum", help="LAT,LON of the datum, degrees."),
    spacing: float = typer.Option(None, "--spacing", help="Track spacing S, m (default: sweep width)."),
    sweep_width: float = typer.Option(None, "--sweep-width", help="Sweep width W, m (default 400)."),
    camera: str = typer.Option(None, "--camera", help="Camera for W (with --altitude)."),
    side: float = typer.Option(4800.0, "--side", help="Side of the square area, m."),
    radius: float = typer.Option(None, "--radius", help="Sector radius, m (default side / 2)."),
    first_course_deg: float = typer.Option(0.0, "--first-course-deg", help="Course of the first leg."),
    altitude: float = typer.Option(400.0, "--altitude", help="Flight altitude above home, m."),
    speed: float = typer.Option(16.0, "--speed", help="Cruise speed for the plan, m/s."),
    out: Path = typer.Option(..., "--out", help="Mission file: .plan (QGroundControl) or .geojson."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing file."),
    as_json: bool = typer.Option(False, "--json", help="Machine-readable output."),
) -> None:
    """A standard search pattern around a datum, as a QGroundControl mission or GeoJSON."""
    from seacam.geometry import LocalFrame
    from seacam.search.export import parse_datum, qgc_plan, waypoints_geojson, write_json
    from seacam.search.patterns import expanding_square, parallel_track, sector_search

    lat, lon = parse_datum(datum)
    if not speed > 0:
        raise BadInputError("speed", f"must be > 0, got {speed:g}")
    width, _ = _sweep(sweep_width, camera, altitude if camera else None, None)
    track = width if spacing is None else spacing
    first = math.radians(first_course_deg)
    if kind == "expanding-square":
        waypoints = expanding_square(track, side, first_course_rad=first)
    elif kind == "sector":
        waypoints = sector_search(side / 2.0 if radius is None else radius, first_course_rad=first)
    elif kind == "parallel":
        waypoints = parallel_track(track, (-side / 2, -side / 2), (side, side))
    else:
        raise BadInputError("pattern", f"must be expanding-square, sector or parallel, got {kind!r}")
    frame = LocalFrame(lat, lon)
    suffix = out.suffix.lower()
    if suffix == ".plan":
        document = qgc_plan(frame, waypoints, altitude, speed)
    elif suffix in (".geojson", ".json"):
        document = waypoints_geojson(frame, waypoints, altitude, kind)
    else:
        raise BadInputError("out", f"must end in .plan or .geojson, got {out.name}")
    write_json(out, document, force)
    import numpy as np

    length = float(np.sum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1)))
    if kind == "sector":
        track = None
    report = {"pattern": kind, "waypoints": len(waypoints), "track_spacing_m": track,
              "route_km": length / 1000, "flight_min_at_speed": length / speed / 60, "file": str(out)}
    if as_json:
        _echo_json(report)
        return
    spacing_text = "legs of the sector radius" if track is None else f"track spacing {track:.0f} m"
    typer.echo(f"{kind}: {len(waypoints)} waypoints, {spacing_text}, "
               f"route {length / 1000:.1f} km ({length / speed / 60:.0f} min at {speed:g} m/s)")
    typer.echo(f"wrote {out}")


@app.command("simulate")
def simulate_cmd(
    uavs: int = typer.Option(3, "--uavs", help="Number of UAVs."),
    minutes: float = typer.Option(20.0, "--minutes", help="Mission minutes after the first reward."),
    wind: str = typer.Option("9.9@45", "--wind", help="SPEED@TO_DEG, m/s and the direction it blows to."),
    runs: int = typer.Option(1, "--runs", help="Seeded runs."),
    seed: int = typer.Option(0, "--seed", help="Base seed."),
    out: Path = typer.Option(None, "--out", help="Folder for pos.csv, pos.png, map.png, mission.geojson."),
    datum: str = typer.Option(DEFAULT_DATUM, "--datum", help="LAT,LON of the datum for GeoJSON."),
    animate: str = typer.Option(None, "--animate", help="Also write mission.gif or mission.html (gif|html)."),
    speed: float = typer.Option(16.0, "--speed", help="Search speed V for the area, m/s."),
    endurance_min: float = typer.Option(None, "--endurance-min", help="On-scene endurance for the area, min."),
    search_endurance_min: float = typer.Option(None, "--search-endurance-min",
                                               help="Search endurance T, min (default 60)."),
    sweep_width: float = typer.Option(None, "--sweep-width", help="Sweep width W, m (default 400)."),
    camera: str = typer.Option(None, "--camera", help="Camera for W and R_e (with --altitude)."),
    altitude: float = typer.Option(None, "--altitude", help="Search altitude for --camera, m."),
    sensor_radius: float = typer.Option(None, "--sensor-radius", help="R_e, m (default W/2 or from the camera)."),
    cell: float = typer.Option(100.0, "--cell", help="Cell width, m."),
    poc_model: str = typer.Option("a19", "--poc-model", help="a19 or iamsar."),
    poc_map: Path = typer.Option(None, "--poc-map", help="User POC map (.csv with --cell, or GeoTIFF)."),
    particles: int = typer.Option(384, "--particles"),
    iterations: int = typer.Option(35, "--iterations"),
    time_budget_ms: float = typer.Option(None, "--time-budget-ms", help="Time-bounded PSO instead of fixed iterations."),
    airspeed_min: float = typer.Option(12.0, "--airspeed-min"),
    airspeed_max: float = typer.Option(22.0, "--airspeed-max"),
    roll_max_deg: float = typer.Option(45.0, "--roll-max-deg"),
    separation: float = typer.Option(100.0, "--separation", help="r_c, m."),
    delay: float = typer.Option(0.4, "--delay", help="Solve + message delay compensated, s."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
    as_json: bool = typer.Option(False, "--json", help="Machine-readable output."),
) -> None:
    """Fly MPC-planned UAVs over the POC grid (progress bar); POS curve, map, GeoJSON."""
    from seacam.search.experiment import run_mpc, summarise

    width, radius = _sweep(sweep_width, camera, altitude, sensor_radius)
    grid, figures, centre = _grid(speed, endurance_min, width, 1, cell, poc_model, poc_map,
                                  search_endurance_min)
    scenario = _scenario(grid, width, radius, wind, uavs, minutes, particles, iterations,
                         time_budget_ms, airspeed_min, airspeed_max, roll_max_deg, separation, delay)
    lat, lon = centre if centre is not None else _parse(datum)
    names = ["pos.csv", "pos.png", "map.png", "mission.geojson", "summary.json"]
    if animate is not None:
        if animate not in ("gif", "html"):
            raise BadInputError("animate", f"must be gif or html, got {animate!r}")
        names.append(f"mission.{animate}")
    if out is not None:
        from seacam.search.export import check_writable

        for name in names:
            check_writable(out / name, force)
    with _progress() as bar:
        task = bar.add_task(f"{uavs} UAV(s), {runs} run(s)", total=1.0)
        results = run_mpc(scenario, uavs, runs, seed,
                          progress=lambda k, d, t: bar.update(task, completed=(k + d / t) / runs))
    label = f"MPC x{uavs}"
    summary = {"uavs": uavs, "grid": list(grid.shape), **figures, **summarise(results, 0.5, minutes)}
    summary["files"] = _write_outputs(out, names, grid, {label: results}, results[0], minutes,
                                      lat, lon, animate, force, summary) if out else []
    if as_json:
        _echo_json(summary)
        return
    _print_summary({label: summary}, minutes)
    for path in summary["files"]:
        typer.echo(f"wrote {path}")


def _parse(datum):
    from seacam.search.export import parse_datum

    return parse_datum(datum)


def _write_outputs(out, names, grid, curves, first, minutes, lat, lon, animate, force, summary):
    from seacam.geometry import LocalFrame
    from seacam.search.export import mission_geojson, pos_table_csv, write_json, write_text
    from seacam.search.plots import animation_bytes, map_figure, pos_figure, save_figure

    files = [write_text(out / "pos.csv", pos_table_csv(curves, minutes), force),
             save_figure(pos_figure(curves, minutes), out / "pos.png", force),
             save_figure(map_figure(grid, first, title=f"{first.label}, first run"), out / "map.png", force),
             write_json(out / "mission.geojson", mission_geojson(LocalFrame(lat, lon), grid, [first]), force)]
    if animate is not None:
        files.append(animation_bytes(grid, first, out / f"mission.{animate}", force))
    files.append(out / "summary.json")
    summary = dict(summary, files=[str(f) for f in files])
    write_json(out / "summary.json", _clean(summary), force)
    return [str(f) for f in files]


def _print_summary(rows: dict, minutes: float) -> None:
    typer.echo(f"{'profile':<28} {'runs':>4} {'t(50% POS) min':>15} {f'POS @ {minutes:g} min':>13}"
               f" {'airspeed m/s':>12}")
    for label, s in rows.items():
        t50 = s.get("minutes_to_50pct")
        t50_text = f"{t50:15.2f}" if t50 is not None and math.isfinite(t50) else f"{'not reached':>15}"
        typer.echo(f"{label:<28} {s['runs']:>4} {t50_text} {s[f'pos_at_{minutes:g}min']:>13.3f}"
                   f" {s['mean_airspeed_mps']:>12.1f}")


@app.command("compare")
def compare_cmd(
    uavs: str = typer.Option("1,2,3", "--uavs", help="Comma-separated UAV counts."),
    baseline: str = typer.Option("expanding-square", "--baseline",
                                 help="Comma-separated patterns: expanding-square, sector, parallel."),
    runs: int = typer.Option(5, "--runs", help="Seeded runs per UAV count."),
    minutes: float = typer.Option(20.0, "--minutes", help="Mission minutes after the first reward."),
    wind: str = typer.Option("9.9@45", "--wind", help="SPEED@TO_DEG."),
    seed: int = typer.Option(0, "--seed"),
    spacing: float = typer.Option(None, "--spacing", help="Pattern track spacing, m (default: sweep width)."),
    pattern_airspeed: float = typer.Option(None, "--pattern-airspeed",
                                           help="Pattern airspeed, m/s (default: the MPC's mean)."),
    sweep_width: float = typer.Option(None, "--sweep-width", help="Sweep width W, m (default 400)."),
    cell: float = typer.Option(100.0, "--cell"),
    speed: float = typer.Option(16.0, "--speed"),
    endurance_min: float = typer.Option(None, "--endurance-min", help="On-scene endurance, min."),
    search_endurance_min: float = typer.Option(None, "--search-endurance-min", help="T, min (default 60)."),
    particles: int = typer.Option(384, "--particles"),
    iterations: int = typer.Option(35, "--iterations"),
    airspeed_min: float = typer.Option(12.0, "--airspeed-min"),
    airspeed_max: float = typer.Option(22.0, "--airspeed-max"),
    roll_max_deg: float = typer.Option(45.0, "--roll-max-deg"),
    out: Path = typer.Option(None, "--out", help="Folder for compare.csv, pos.png, summary.json."),
    force: bool = typer.Option(False, "--force"),
    as_json: bool = typer.Option(False, "--json", help="Machine-readable output."),
) -> None:
    """Time to 50% POS and POS at --minutes for MPC with each UAV count and the baselines."""
    from seacam.search.experiment import run_mpc, run_pattern, summarise

    try:
        counts = [int(x) for x in uavs.split(",") if x.strip()]
    except ValueError:
        raise BadInputError("uavs", f"must be comma-separated integers, got {uavs!r}") from None
    if not counts:
        raise BadInputError("uavs", "needs at least one UAV count")
    kinds = [k.strip() for k in baseline.split(",") if k.strip()]
    width, radius = _sweep(sweep_width, None, None, None)
    grid, _, _ = _grid(speed, endurance_min, width, 1, cell, "a19", None, search_endurance_min)
    scenario = _scenario(grid, width, radius, wind, max(counts), minutes, particles, iterations,
                         None, airspeed_min, airspeed_max, roll_max_deg, 100.0, 0.4)
    if out is not None:
        from seacam.search.export import check_writable

        for name in ("compare.csv", "pos.png", "summary.json"):
            check_writable(out / name, force)
    curves, rows = {}, {}
    with _progress() as bar:
        total = sum(counts) * runs
        task = bar.add_task("MPC missions", total=total)
        done = 0
        for n in counts:
            results = run_mpc(scenario, n, runs, seed,
                              progress=lambda k, d, t, n=n, base=done: bar.update(
                                  task, completed=base + n * (k + d / t)))
            done += n * runs
            curves[f"MPC x{n}"] = results
            rows[f"MPC x{n}"] = summarise(results, 0.5, minutes)
    airspeed = pattern_airspeed
    if airspeed is None:
        airspeed = rows[f"MPC x{min(counts)}"]["mean_airspeed_mps"]
    for kind in kinds:
        result = run_pattern(scenario, kind, airspeed, spacing)
        curves[result.label] = [result]
        rows[result.label] = summarise([result], 0.5, minutes)
    base = rows.get("MPC x1", {}).get("minutes_to_50pct")
    for label, row in rows.items():
        t50 = row["minutes_to_50pct"]
        row["speedup_vs_1uav_at_50pct"] = (base / t50 if base and t50 and math.isfinite(base)
                                           and math.isfinite(t50) else None)
    files = []
    if out is not None:
        from seacam.search.export import write_json, write_text
        from seacam.search.plots import pos_figure, save_figure

        lines = ["profile,runs,minutes_to_50pct,pos_at_min,mean_airspeed_mps,speedup_vs_1uav"]
        for label, row in rows.items():
            lines.append(",".join(str(_clean(v)) if v is not None else "" for v in (
                label, row["runs"], row["minutes_to_50pct"], row[f"pos_at_{minutes:g}min"],
                row["mean_airspeed_mps"], row["speedup_vs_1uav_at_50pct"])))
        files.append(str(write_text(out / "compare.csv", "\n".join(lines) + "\n", force)))
        files.append(str(save_figure(pos_figure(curves, minutes), out / "pos.png", force)))
        files.append(str(out / "summary.json"))
        write_json(out / "summary.json", _clean({"profiles": rows, "files": files}), force)
    if as_json:
        _echo_json({"profiles": rows, "pattern_airspeed_mps": airspeed, "files": files})
        return
    _print_summary(rows, minutes)
    for label, row in rows.items():
        if row["speedup_vs_1uav_at_50pct"] is not None and label != "MPC x1":
            typer.echo(f"speed-up of {label} over MPC x1 at 50% POS: {row['speedup_vs_1uav_at_50pct']:.2f}")
    for path in files:
        typer.echo(f"wrote {path}")
