"""Mission files: QGroundControl plan and GeoJSON round trips, CSV."""

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from seacam.errors import BadInputError
from seacam.geometry import LocalFrame
from seacam.search.area import poc_eq_a19
from seacam.search.export import (mission_geojson, parse_datum, plans_geojson, plans_kml, pos_table_csv,
                                  qgc_plan, waypoints_geojson, write_json)
from seacam.search.mission import MissionResult
from seacam.search.patterns import expanding_square

ATOL_M = 0.05  # 7-decimal degrees round to ~1 cm


def check_qgc_plan(plan: dict) -> None:
    """The fields of QGroundControl's documented plan file format ("Plan File Format",
    docs.qgroundcontrol.com, file_formats/plan): written from that page, not from our writer."""
    assert set(plan) >= {"fileType", "geoFence", "groundStation", "mission", "rallyPoints", "version"}
    assert plan["fileType"] == "Plan" and plan["version"] == 1 and isinstance(plan["groundStation"], str)
    mission = plan["mission"]
    assert set(mission) >= {"cruiseSpeed", "firmwareType", "hoverSpeed", "items", "plannedHomePosition",
                            "vehicleType", "version"}
    assert mission["version"] == 2
    assert all(isinstance(mission[k], (int, float)) for k in ("cruiseSpeed", "hoverSpeed"))
    assert isinstance(mission["firmwareType"], int) and isinstance(mission["vehicleType"], int)
    home = mission["plannedHomePosition"]
    assert len(home) == 3 and -90 <= home[0] <= 90 and -180 <= home[1] <= 180
    for item in mission["items"]:
        assert item["type"] == "SimpleItem"
        assert set(item) >= {"autoContinue", "command", "doJumpId", "frame", "params", "type"}
        assert isinstance(item["autoContinue"], bool) and isinstance(item["command"], int)
        assert isinstance(item["frame"], int) and isinstance(item["doJumpId"], int)
        assert len(item["params"]) == 7
        assert all(v is None or isinstance(v, (int, float)) for v in item["params"])
    assert [i["doJumpId"] for i in mission["items"]] == list(range(1, len(mission["items"]) + 1))
    fence = plan["geoFence"]
    assert fence["version"] == 2 and isinstance(fence["circles"], list)
    for polygon in fence["polygons"]:
        assert polygon["version"] == 1 and isinstance(polygon["inclusion"], bool)
        assert len(polygon["polygon"]) >= 3 and all(len(p) == 2 for p in polygon["polygon"])
    assert plan["rallyPoints"]["version"] == 2 and isinstance(plan["rallyPoints"]["points"], list)


def test_qgc_plan_meets_the_format_and_round_trips(tmp_path):
    frame = LocalFrame(63.7, 9.0)
    waypoints = expanding_square(400.0, 2000.0)
    fence = np.array([[-1, -1], [-1, 1], [1, 1], [1, -1], [-1, -1]]) * 1000.0
    home = np.array([-1500.0, 1500.0])
    path = write_json(tmp_path / "m.plan", qgc_plan(frame, waypoints, 100.0, 16.0, home, fence))
    plan = json.loads(path.read_text())
    check_qgc_plan(plan)
    items = plan["mission"]["items"]
    # takeoff at home, the waypoints at the mission altitude, return to launch
    assert [i["command"] for i in items] == [22] + [16] * len(waypoints) + [20]
    assert all(i["frame"] == 3 for i in items)
    assert all(i["params"][6] == 100.0 for i in items[:-1])
    lat = np.array([i["params"][4] for i in items[1:-1]])
    lon = np.array([i["params"][5] for i in items[1:-1]])
    back = frame.geodetic_to_ned(lat, lon, 0.0)
    np.testing.assert_allclose(back[:, :2], waypoints, atol=ATOL_M)
    home_lat, home_lon, _ = plan["mission"]["plannedHomePosition"]
    np.testing.assert_allclose(frame.geodetic_to_ned(home_lat, home_lon, 0.0).ravel()[:2], home, atol=ATOL_M)
    assert items[0]["params"][4:6] == [home_lat, home_lon]
    (polygon,) = plan["geoFence"]["polygons"]
    assert polygon["inclusion"] is True and len(polygon["polygon"]) == 4
    corners = frame.geodetic_to_ned(*np.array(polygon["polygon"]).T, 0.0)[:, :2]
    np.testing.assert_allclose(corners, fence[:4], atol=ATOL_M)
    with pytest.raises(BadInputError, match="exists"):
        write_json(tmp_path / "m.plan", plan)


def test_kml_and_geojson_hold_the_same_routes():
    frame = LocalFrame(-33.9, 151.3)
    routes = [np.array([[0.0, 0.0], [1000.0, 0.0]]), np.array([[0.0, 500.0], [800.0, 900.0], [0.0, 900.0]])]
    homes = [np.array([-300.0, 0.0]), np.array([-300.0, 500.0])]
    fence = np.array([[-1, -1], [-1, 1], [1, 1], [1, -1], [-1, -1]]) * 1200.0
    doc = plans_geojson(frame, routes, 90.0, homes, fence, "test")
    root = ET.fromstring(plans_kml(frame, routes, 90.0, homes, fence, "test"))
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    lines = root.findall(".//k:LineString/k:coordinates", ns)
    assert len(lines) == 2 and len(root.findall(".//k:Polygon", ns)) == 1
    for text, route, home in zip(lines, routes, homes):
        lon, lat, alt = np.array([[float(v) for v in c.split(",")] for c in text.text.split()]).T
        assert np.all(alt == 90.0)
        np.testing.assert_allclose(frame.geodetic_to_ned(lat, lon, 0.0)[:, :2],
                                   np.vstack([home, route, home]), atol=ATOL_M)
    plans = [f for f in doc["features"] if f["properties"]["kind"] == "plan"]
    assert [f["properties"]["uav"] for f in plans] == [0, 1]
    # route length home -> waypoints -> home, by hand
    assert plans[1]["properties"]["route_m"] == pytest.approx(
        300 + math.hypot(800, 400) + 800 + math.hypot(300, 400), abs=1e-6)


def test_geojson_of_a_pattern_and_of_a_mission():
    frame = LocalFrame(-33.9, 151.3)
    waypoints = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 500.0]])
    doc = json.loads(json.dumps(waypoints_geojson(frame, waypoints, 300.0, "test")))
    assert doc["type"] == "FeatureCollection"
    route = doc["features"][0]["geometry"]["coordinates"]
    lon, lat = np.array(route).T
    np.testing.assert_allclose(frame.geodetic_to_ned(lat, lon, 0.0)[:, :2], waypoints, atol=ATOL_M)
    grid = poc_eq_a19((8, 8), 100.0)
    times = np.arange(0, 5.01, 0.1)
    track = np.zeros((1, len(times), 5))
    track[0, :, 0] = times * 10.0
    result = MissionResult(times, np.linspace(0, 0.1, len(times)), 1.0, track,
                           [(0.4, 0, np.zeros((3, 2)))], np.zeros((8, 8), bool), np.inf, np.zeros(1))
    doc = mission_geojson(frame, grid, [result])
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    assert kinds.count("track") == 1 and kinds.count("plan") == 1 and "search_area" in kinds
    area = doc["features"][0]["geometry"]["coordinates"][0]
    assert area[0] == area[-1] and len(area) == 5
    json.dumps(doc, allow_nan=False)
    csv_text = pos_table_csv({"MPC x1": [result]}, 0.05, step_s=1.0)
    header, *rows = csv_text.strip().split("\n")
    assert header == "mission_time_min,MPC x1_run0,MPC x1_mean"
    assert len(rows) == 4


@pytest.mark.parametrize("text", ["63.7", "63.7,abc", "91,0", "0,400"])
def test_bad_datum(text):
    with pytest.raises(BadInputError, match="datum"):
        parse_datum(text)
