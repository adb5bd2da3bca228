"""Flight plans from search routes: a flown track as waypoints, route lengths against the
endurance, and the plan files (QGroundControl .plan per UAV, KML, GeoJSON) of one mission."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from seacam.search.export import plans_geojson, plans_kml, qgc_plan, route_length_m, write_json, write_text

__all__ = ["PLAN_TOLERANCE_M", "FENCE_MARGIN_M", "simplified_route", "track_routes",
           "route_lengths_over_endurance", "write_plans"]

PLAN_TOLERANCE_M = 10.0  # a flown track's waypoints stay within this of it
FENCE_MARGIN_M = 200.0   # the inclusion fence reaches this far beyond the area and the take-offs


def simplified_route(track_ne: np.ndarray, tolerance_m: float) -> np.ndarray:
    """(N, 2) north-east waypoints of a flown track (M, 2), metres: shapely's
    Douglas-Peucker keeps them within ``tolerance_m`` of it."""
    from shapely.geometry import LineString

    return np.asarray(LineString(track_ne).simplify(tolerance_m, preserve_topology=False).coords)


def track_routes(result, tolerance_m: float) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(routes, homes) of a simulated mission: each UAV's track as waypoints after its
    first point, and that first point (the loiter exit) as its take-off."""
    routes = [simplified_route(track[:, :2], tolerance_m)[1:] for track in result.tracks]
    homes = [track[0, :2] for track in result.tracks]
    return routes, homes


def route_lengths_over_endurance(routes, homes, speed_mps: float,
                                 endurance_min: float | None) -> tuple[list[float], list[str]]:
    """Each route's length (m, from its home where given) and a sentence for each route
    longer than ``endurance_min`` at ``speed_mps`` (none when the endurance is None)."""
    lengths = [route_length_m(r, None if homes is None else homes[k]) for k, r in enumerate(routes)]
    too_long = []
    if endurance_min is not None:
        for k, length in enumerate(lengths):
            minutes = length / speed_mps / 60.0
            if minutes > endurance_min:
                too_long.append(f"UAV {k}'s route is {length / 1000:.1f} km, {minutes:.1f} min at {speed_mps:g} m/s, "
                                f"longer than the endurance of {endurance_min:g} min")
    return lengths, too_long


def write_plans(out: Path, frame, routes, homes, altitude_m: float, speed_mps: float, fence_ne: np.ndarray,
                name: str, force: bool) -> list[str]:
    """uav{k}.plan (QGroundControl) per UAV, plans.kml and plans.geojson, into ``out``;
    ``altitude_m`` above the take-off, ``fence_ne`` the area's outline (north, east, m)."""
    if homes is not None:  # the take-off must lie inside the inclusion fence too
        points = np.vstack([fence_ne, *[np.reshape(h, (1, 2)) for h in homes]])
        (n0, e0), (n1, e1) = points.min(axis=0) - FENCE_MARGIN_M, points.max(axis=0) + FENCE_MARGIN_M
        fence_ne = np.array([[n0, e0], [n0, e1], [n1, e1], [n1, e0], [n0, e0]])
    files = []
    for k, route in enumerate(routes):
        home = None if homes is None else homes[k]
        plan = qgc_plan(frame, route, altitude_m, speed_mps, home, fence_ne)
        files.append(str(write_json(out / f"uav{k}.plan", plan, force)))
    files.append(str(write_text(out / "plans.kml", plans_kml(frame, routes, altitude_m, homes, fence_ne, name),
                                force)))
    files.append(str(write_json(out / "plans.geojson",
                                plans_geojson(frame, routes, altitude_m, homes, fence_ne, name), force)))
    return files
