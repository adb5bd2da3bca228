"""Files operators use: POS-versus-time CSV, GeoJSON of tracks and plans, QGroundControl
``.plan`` missions. Positions are local north/east metres around a datum; geographic
coordinates come from :class:`seacam.geometry.LocalFrame` (WGS84, pyproj).

Writers are atomic (:mod:`seacam.io.atomic`) and refuse to overwrite an existing file
unless ``force``.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from seacam.errors import BadInputError
from seacam.io.atomic import atomic_write_bytes, check_writable
from seacam.io.jsonfile import dumps_json

__all__ = ["parse_datum", "write_text", "write_json", "write_bytes",
           "pos_table_csv", "mission_geojson", "waypoints_geojson", "qgc_plan",
           "route_length_m", "plans_geojson", "plans_kml", "MAV_CMD_NAV_TAKEOFF",
           "MAV_CMD_NAV_WAYPOINT", "MAV_CMD_NAV_RETURN_TO_LAUNCH", "MAV_FRAME_GLOBAL_RELATIVE_ALT"]

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_TAKEOFF = 22
#: Minimum climb pitch of a fixed-wing take-off (MAV_CMD_NAV_TAKEOFF param 1), degrees.
TAKEOFF_PITCH_DEG = 15
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_TYPE_FIXED_WING = 1


def parse_datum(text: str) -> tuple[float, float]:
    """``"LAT,LON"`` in degrees -> (lat_deg, lon_deg)."""
    parts = str(text).split(",")
    try:
        lat, lon = (float(p) for p in parts)
    except ValueError:
        raise BadInputError("datum", f"must be LAT,LON in degrees, got {text!r}") from None
    if not (math.isfinite(lat) and -90.0 <= lat <= 90.0):
        raise BadInputError("datum", f"latitude must be in [-90, 90], got {text!r}")
    if not (math.isfinite(lon) and -180.0 <= lon <= 360.0):
        raise BadInputError("datum", f"longitude must be in [-180, 360], got {text!r}")
    return lat, lon


def write_bytes(path: Path, data: bytes, force: bool = False, option: str = "--out") -> Path:
    """Write ``data`` atomically (seacam.io), refusing to overwrite unless ``force``."""
    path = check_writable(path, force, option)
    atomic_write_bytes(path, data)
    return path


def write_text(path: Path, text: str, force: bool = False, option: str = "--out") -> Path:
    return write_bytes(path, text.encode("utf-8"), force, option)


def write_json(path: Path, obj, force: bool = False, option: str = "--out") -> Path:
    """JSON (indented, NaN written as null) written atomically."""
    return write_text(path, dumps_json(obj) + "\n", force, option)


def pos_table_csv(curves: dict[str, list], minutes: float, step_s: float = 10.0) -> str:
    """CSV of POS versus mission time: a ``mission_time_min`` column, one column per run
    (``label_run``) and a mean per label. ``curves[label]`` is a list of MissionResult."""
    from seacam.search.mission import pos_at_min

    times = np.arange(0.0, minutes * 60.0 + 1e-9, step_s) / 60.0
    columns, names = [times], ["mission_time_min"]
    for label, results in curves.items():
        values = np.array([[pos_at_min(r, t) for t in times] for r in results])
        for k, row in enumerate(values):
            columns.append(row)
            names.append(f"{label}_run{k}")
        columns.append(values.mean(axis=0))
        names.append(f"{label}_mean")
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(names)
    for row in np.stack(columns, axis=1):
        writer.writerow([f"{row[0]:.4f}"] + [f"{v:.6f}" for v in row[1:]])
    return out.getvalue()


def _lonlat(frame, points_ne) -> list:
    points_ne = np.asarray(points_ne, float).reshape(-1, 2)
    ned = np.column_stack([points_ne, np.zeros(len(points_ne))])
    lat, lon, _ = frame.ned_to_geodetic(ned)
    return [[round(float(x), 7), round(float(y), 7)] for x, y in zip(lon, lat)]


def mission_geojson(frame, grid, results, plans_per_uav: int = 20) -> dict:
    """GeoJSON FeatureCollection: the search area, each UAV's flown track (1 s samples)
    and up to ``plans_per_uav`` planned paths per UAV, for a list of MissionResult."""
    features = [{
        "type": "Feature",
        "properties": {"kind": "search_area", "cells": list(grid.shape), "cell_m": grid.cell_m},
        "geometry": {"type": "Polygon", "coordinates": [_lonlat(frame, grid.corners_ne())]},
    }, {
        "type": "Feature", "properties": {"kind": "datum"},
        "geometry": {"type": "Point", "coordinates": [frame.lon_deg, frame.lat_deg]},
    }]
    for run, result in enumerate(results):
        stride = max(1, int(round(1.0 / max(np.median(np.diff(result.times_s)), 1e-6))))
        for uav, track in enumerate(result.tracks):
            features.append({
                "type": "Feature",
                "properties": {"kind": "track", "run": run, "uav": uav, "label": result.label,
                               "start_time_s": 0.0, "sample_s": float(stride * np.diff(result.times_s[:2])[0]),
                               "mission_start_s": result.t_first_s},
                "geometry": {"type": "LineString", "coordinates": _lonlat(frame, track[::stride, :2])},
            })
        by_uav: dict[int, list] = {}
        for t0, uav, path in result.plans:
            by_uav.setdefault(uav, []).append((t0, path))
        for uav, items in by_uav.items():
            step = max(1, len(items) // plans_per_uav)
            for t0, path in items[::step]:
                features.append({
                    "type": "Feature",
                    "properties": {"kind": "plan", "run": run, "uav": uav, "t0_s": float(t0)},
                    "geometry": {"type": "LineString", "coordinates": _lonlat(frame, path)},
                })
    return {"type": "FeatureCollection", "features": features}


def waypoints_geojson(frame, waypoints_ne, altitude_m: float, name: str) -> dict:
    """GeoJSON of a pattern: the route as a LineString and each waypoint as a Point."""
    coords = _lonlat(frame, waypoints_ne)
    features = [{"type": "Feature", "properties": {"kind": "route", "name": name,
                                                   "altitude_m": altitude_m},
                 "geometry": {"type": "LineString", "coordinates": coords}}]
    for k, c in enumerate(coords):
        features.append({"type": "Feature", "properties": {"kind": "waypoint", "index": k},
                         "geometry": {"type": "Point", "coordinates": c}})
    return {"type": "FeatureCollection", "features": features}


def route_length_m(waypoints_ne, home_ne=None) -> float:
    """Length of a route (m): from ``home_ne`` through the waypoints and back to it, or
    along the waypoints alone when there is no home."""
    points = np.asarray(waypoints_ne, float).reshape(-1, 2)
    if home_ne is not None:
        home = np.asarray(home_ne, float).reshape(1, 2)
        points = np.vstack([home, points, home])
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def _simple_item(jump_id: int, command: int, params: list) -> dict:
    return {"autoContinue": True, "command": command, "doJumpId": jump_id,
            "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT, "params": params, "type": "SimpleItem"}


def qgc_plan(frame, waypoints_ne, altitude_m: float, cruise_speed_mps: float,
             home_ne=None, fence_ne=None) -> dict:
    """A QGroundControl plan file (``fileType`` Plan, version 1; QGC's "Plan File Format").

    The mission (version 2, ArduPilot fixed-wing): MAV_CMD_NAV_TAKEOFF (22) at the home
    position to ``altitude_m``, one MAV_CMD_NAV_WAYPOINT (16) per waypoint at
    ``altitude_m``, MAV_CMD_NAV_RETURN_TO_LAUNCH (20); every item in frame 3 (global,
    altitude relative to home). The planned home is ``home_ne`` (default: the first
    waypoint); ``fence_ne`` (a closed (P, 2) outline, e.g. the search area) becomes an
    inclusion geofence polygon.
    """
    if not (math.isfinite(altitude_m) and altitude_m > 0):
        raise BadInputError("altitude_m", f"must be > 0, got {altitude_m}")
    if not (math.isfinite(cruise_speed_mps) and cruise_speed_mps > 0):
        raise BadInputError("speed_mps", f"must be > 0, got {cruise_speed_mps}")
    coords = _lonlat(frame, waypoints_ne)
    if not coords:
        raise BadInputError("waypoints", "a plan needs at least one waypoint")
    home = _lonlat(frame, home_ne)[0] if home_ne is not None else coords[0]
    alt = float(altitude_m)
    items = [_simple_item(1, MAV_CMD_NAV_TAKEOFF, [TAKEOFF_PITCH_DEG, 0, 0, None, home[1], home[0], alt])]
    for lon, lat in coords:
        items.append(_simple_item(len(items) + 1, MAV_CMD_NAV_WAYPOINT, [0, 0, 0, None, lat, lon, alt]))
    items.append(_simple_item(len(items) + 1, MAV_CMD_NAV_RETURN_TO_LAUNCH, [0, 0, 0, 0, 0, 0, 0]))
    polygons = []
    if fence_ne is not None:
        outline = _lonlat(frame, fence_ne)
        if outline[0] == outline[-1]:
            outline = outline[:-1]  # QGC's polygons are implicitly closed
        polygons.append({"inclusion": True, "polygon": [[lat, lon] for lon, lat in outline], "version": 1})
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": polygons, "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": float(cruise_speed_mps),
            "firmwareType": MAV_AUTOPILOT_ARDUPILOTMEGA,
            "hoverSpeed": 5,
            "items": items,
            "plannedHomePosition": [home[1], home[0], 0],
            "vehicleType": MAV_TYPE_FIXED_WING,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }


def plans_geojson(frame, routes_ne, altitude_m: float, homes_ne=None, fence_ne=None,
                  name: str = "") -> dict:
    """GeoJSON of the plans of several UAVs: the geofence polygon (if any) and, per UAV,
    its route (home, waypoints, home) as a LineString with ``uav`` and ``altitude_m``."""
    features = []
    if fence_ne is not None:
        features.append({"type": "Feature", "properties": {"kind": "geofence"},
                         "geometry": {"type": "Polygon", "coordinates": [_lonlat(frame, fence_ne)]}})
    for uav, route in enumerate(routes_ne):
        points = np.asarray(route, float).reshape(-1, 2)
        if homes_ne is not None:
            home = np.asarray(homes_ne[uav], float).reshape(1, 2)
            points = np.vstack([home, points, home])
        features.append({"type": "Feature",
                         "properties": {"kind": "plan", "uav": uav, "name": name, "altitude_m": float(altitude_m),
                                        "route_m": route_length_m(points)},
                         "geometry": {"type": "LineString", "coordinates": _lonlat(frame, points)}})
    return {"type": "FeatureCollection", "features": features}


def plans_kml(frame, routes_ne, altitude_m: float, homes_ne=None, fence_ne=None, name: str = "") -> str:
    """KML 2.2 of the same plans as :func:`plans_geojson`: one Placemark LineString per UAV
    at ``altitude_m`` relative to the ground (the sea), and the geofence as a Polygon."""
    doc = plans_geojson(frame, routes_ne, altitude_m, homes_ne, fence_ne, name)
    alt = float(altitude_m)

    def coords(points, height):
        return " ".join(f"{lon:.7f},{lat:.7f},{height:g}" for lon, lat in points)

    marks = []
    for feature in doc["features"]:
        geometry = feature["geometry"]
        if feature["properties"]["kind"] == "geofence":
            marks.append("<Placemark><name>search area (geofence)</name><Polygon><outerBoundaryIs><LinearRing>"
                         f"<coordinates>{coords(geometry['coordinates'][0], 0)}</coordinates>"
                         "</LinearRing></outerBoundaryIs></Polygon></Placemark>")
        else:
            uav = feature["properties"]["uav"]
            marks.append(f"<Placemark><name>{escape(name)} UAV {uav}</name><LineString>"
                         "<altitudeMode>relativeToGround</altitudeMode>"
                         f"<coordinates>{coords(geometry['coordinates'], alt)}</coordinates>"
                         "</LineString></Placemark>")
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<kml xmlns="http://www.opengis.net/kml/2.2">'
            f"<Document><name>{escape(name)}</name>" + "".join(marks) + "</Document></kml>\n")
