"""Mission files: QGroundControl plan and GeoJSON round trips, CSV."""

import json

import numpy as np
import pytest

from seacam.errors import BadInputError
from seacam.geometry import LocalFrame
from seacam.search.area import poc_eq_a19
from seacam.search.export import (mission_geojson, parse_datum, pos_table_csv, qgc_plan,
                                  waypoints_geojson, write_json)
from seacam.search.mission import MissionResult
from seacam.search.patterns import expanding_square

ATOL_M = 0.05  # 7-decimal degrees round to ~1 cm


def test_qgc_plan_round_trips_with_waypoints_in_order(tmp_path):
    frame = LocalFrame(63.7, 9.0)
    waypoints = expanding_square(400.0, 2000.0)
    path = write_json(tmp_path / "m.plan", qgc_plan(frame, waypoints, 400.0, 16.0))
    plan = json.loads(path.read_text())
    assert plan["fileType"] == "Plan" and plan["version"] == 1
    assert plan["groundStation"] == "QGroundControl"
    assert plan["geoFence"]["polygons"] == [] and plan["rallyPoints"]["points"] == []
    mission = plan["mission"]
    assert len(mission["plannedHomePosition"]) == 3
    items = mission["items"]
    assert [i["doJumpId"] for i in items] == list(range(1, len(waypoints) + 1))
    assert all(i["command"] == 16 and i["frame"] == 3 and i["type"] == "SimpleItem" for i in items)
    lat = np.array([i["params"][4] for i in items])
    lon = np.array([i["params"][5] for i in items])
    assert all(i["params"][6] == 400.0 for i in items)
    back = frame.geodetic_to_ned(lat, lon, 0.0)
    np.testing.assert_allclose(back[:, :2], waypoints, atol=ATOL_M)
    with pytest.raises(BadInputError, match="exists"):
        write_json(tmp_path / "m.plan", plan)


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
