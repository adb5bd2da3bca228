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

import numpy as np

from seacam.errors import BadInputError
from seacam.io.atomic import atomic_write_bytes, check_writable
from seacam.io.jsonfile import dumps_json

__all__ = ["parse_datum", "write_text", "write_json", "write_bytes",
           "pos_table_csv", "mission_geojson", "waypoints_geojson", "qgc_plan",
           "MAV_CMD_NAV_WAYPOINT", "MAV_FRAME_GLOBAL_RELATIVE_ALT"]

MAV_CMD_NAV_WAYPOINT = 16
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


def qgc_plan(frame, waypoints_ne, altitude_m: float, cruise_speed_mps: float,
             home_ne=None) -> dict:
    """A QGroundControl plan file (``fileType`` Plan, version 1): one MAV_CMD_NAV_WAYPOINT
    (16) per waypoint in frame 3 (global, altitude relative to home), the planned home
    position at ``home_ne`` (default: the first waypoint), empty geofence and rally points.
    """
    if not altitude_m > 0:
        raise BadInputError("altitude_m", f"must be > 0, got {altitude_m}")
    coords = _lonlat(frame, waypoints_ne)
    home = _lonlat(frame, home_ne)[0] if home_ne is not None else coords[0]
    items = []
    for k, (lon, lat) in enumerate(coords):
        items.append({
            "AMSLAltAboveTerrain": None,
            "Altitude": float(altitude_m),
            "AltitudeMode": 1,
            "autoContinue": True,
            "command": MAV_CMD_NAV_WAYPOINT,
            "doJumpId": k + 1,
            "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
            "params": [0, 0, 0, None, lat, lon, float(altitude_m)],
            "type": "SimpleItem",
        })
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": float(cruise_speed_mps),
            "firmwareType": MAV_AUTOPILOT_ARDUPILOTMEGA,
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": 5,
            "items": items,
            "plannedHomePosition": [home[1], home[0], 0],
            "vehicleType": MAV_TYPE_FIXED_WING,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
