"""``seacam search`` verbs end to end, with --json, and bad input exit code 2."""

import json

import pytest

from seacam.cli import main

SMALL_AREA = ["--speed", "16", "--search-endurance-min", "8", "--sweep-width", "400"]
FAST = ["--particles", "32", "--iterations", "4"]


def _json(capsys):
    out = capsys.readouterr().out.strip().splitlines()
    return json.loads(out[-1])


def test_area_reproduces_the_thesis_area(capsys, tmp_path):
    assert main(["search", "area", "--speed", "16", "--sweep-width", "400", "--json",
                 "--out", str(tmp_path / "a")]) == 0
    report = _json(capsys)
    assert report["area_km2"] == pytest.approx(23.04)
    assert report["cells"] == [48, 48]
    assert (tmp_path / "a" / "poc.csv").exists() and (tmp_path / "a" / "poc.png").exists()
    assert main(["search", "area", "--camera", "ir-640x480-7.5mm", "--altitude", "275.7",
                 "--json"]) == 0
    assert _json(capsys)["sweep_width_m"] == pytest.approx(400.0, rel=1e-3)


def test_pattern_writes_a_plan_and_refuses_to_overwrite(capsys, tmp_path):
    out = tmp_path / "sq.plan"
    args = ["search", "pattern", "expanding-square", "--datum", "63.7,9.0", "--side", "2000",
            "--out", str(out), "--json"]
    assert main(args) == 0
    assert _json(capsys)["waypoints"] == 11
    assert json.loads(out.read_text())["fileType"] == "Plan"
    assert main(args) == 2
    assert "exists" in capsys.readouterr().err
    assert main(args + ["--force"]) == 0
    for kind, name in (("sector", "s.geojson"), ("parallel", "p.plan")):
        assert main(["search", "pattern", kind, "--out", str(tmp_path / name), "--json"]) == 0


def test_simulate_writes_its_outputs(capsys, tmp_path):
    out = tmp_path / "sim"
    assert main(["search", "simulate", "--uavs", "2", "--minutes", "0.5", *SMALL_AREA, *FAST,
                 "--out", str(out), "--animate", "html", "--json"]) == 0
    report = _json(capsys)
    assert report["uavs"] == 2 and report["grid"] == [18, 18]
    for name in ("pos.csv", "pos.png", "map.png", "mission.geojson", "summary.json", "mission.html"):
        assert (out / name).exists(), name
    geo = json.loads((out / "mission.geojson").read_text())
    assert sum(f["properties"]["kind"] == "track" for f in geo["features"]) == 2


def test_simulate_with_a_user_poc_map(capsys, tmp_path):
    path = tmp_path / "poc.csv"
    path.write_text("\n".join(",".join("1" for _ in range(10)) for _ in range(10)) + "\n")
    assert main(["search", "simulate", "--uavs", "1", "--minutes", "0.3", "--poc-map", str(path),
                 *FAST, "--json"]) == 0
    assert _json(capsys)["grid"] == [10, 10]


def test_compare_prints_a_table(capsys):
    assert main(["search", "compare", "--uavs", "1,2", "--runs", "1", "--minutes", "0.5",
                 *SMALL_AREA, *FAST, "--json"]) == 0
    report = _json(capsys)
    assert set(report["profiles"]) == {"MPC x1", "MPC x2", "expanding-square S=400 m"}
    assert main(["search", "compare", "--uavs", "1", "--runs", "1", "--minutes", "0.3",
                 *SMALL_AREA, *FAST]) == 0
    assert "t(50% POS)" in capsys.readouterr().out


@pytest.mark.parametrize("args, field", [
    (["search", "area", "--speed", "0"], "speed"),
    (["search", "area", "--speed", "-3"], "speed"),
    (["search", "simulate", "--airspeed-min", "0"], "airspeed_min"),
    (["search", "simulate", "--airspeed-max", "-5"], "airspeed_max"),
    (["search", "simulate", "--roll-max-deg", "90"], "roll_max_deg"),
    (["search", "simulate", "--wind", "9.9/45"], "wind"),
    (["search", "simulate", "--wind", "15@0"], "wind"),
    (["search", "pattern", "sector", "--datum", "95,0", "--out", "x.plan"], "datum"),
    (["search", "compare", "--uavs", "a,b"], "uavs"),
])
def test_bad_input_exits_2_with_one_line(capsys, args, field):
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]


def test_negative_poc_map_exits_2(capsys, tmp_path):
    path = tmp_path / "neg.csv"
    path.write_text("1,2\n-1,0\n")
    assert main(["search", "simulate", "--poc-map", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "poc_map" in err[0] and ">= 0" in err[0]
