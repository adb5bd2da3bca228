"""``seacam search`` verbs end to end, with --json, and bad input exit code 2."""

import json
import math

import numpy as np
import pytest

from seacam.cli import main

SMALL_AREA = ["--speed-mps", "16", "--search-endurance-min", "8", "--sweep-width-m", "400"]
FAST = ["--particles", "32", "--iterations", "4"]
WHERE = ["--datum", "63.7,9.0", "--altitude-m", "100"]


def _json(capsys):
    out = capsys.readouterr().out.strip().splitlines()
    return json.loads(out[-1])


def test_area_reproduces_the_thesis_area(capsys, tmp_path):
    assert main(["search", "area", "--speed-mps", "16", "--sweep-width-m", "400", "--json",
                 "--out", str(tmp_path / "a")]) == 0
    report = _json(capsys)
    assert report["area_km2"] == pytest.approx(23.04)
    assert report["cells"] == [48, 48]
    assert (tmp_path / "a" / "poc.csv").exists() and (tmp_path / "a" / "poc.png").exists()
    assert main(["search", "area", "--camera", "ir-640x480-7.5mm", "--altitude-m", "275.7",
                 "--json"]) == 0
    assert _json(capsys)["sweep_width_m"] == pytest.approx(400.0, rel=1e-3)


def test_pattern_writes_a_plan_and_refuses_to_overwrite(capsys, tmp_path):
    out = tmp_path / "sq.plan"
    args = ["search", "pattern", "--kind", "expanding-square", "--datum", "63.7,9.0", "--side-m", "2000",
            "--altitude-m", "100", "--out", str(out), "--json"]
    assert main(args) == 0
    assert _json(capsys)["waypoints"] == 11
    assert json.loads(out.read_text())["fileType"] == "Plan"
    assert main(args) == 2
    assert "exists" in capsys.readouterr().err
    assert main(args + ["--force"]) == 0
    for kind, name in (("sector", "s.geojson"), ("parallel", "p.plan")):
        assert main(["search", "pattern", "--kind", kind, *WHERE, "--out", str(tmp_path / name), "--json"]) == 0


def test_simulate_writes_its_outputs(capsys, tmp_path):
    out = tmp_path / "sim"
    assert main(["search", "simulate", "--uavs", "2", "--duration-min", "0.5", *SMALL_AREA, *FAST, *WHERE,
                 "--out", str(out), "--animate", "html", "--json"]) == 0
    report = _json(capsys)
    assert report["uavs"] == 2 and report["grid"] == [18, 18]
    for name in ("pos.csv", "pos.png", "map.png", "mission.geojson", "summary.json", "mission.html",
                 "uav0.plan", "uav1.plan", "plans.kml", "plans.geojson"):
        assert (out / name).exists(), name
    geo = json.loads((out / "mission.geojson").read_text())
    assert sum(f["properties"]["kind"] == "track" for f in geo["features"]) == 2


def test_simulate_with_a_user_poc_map(capsys, tmp_path):
    path = tmp_path / "poc.csv"
    path.write_text("\n".join(",".join("1" for _ in range(10)) for _ in range(10)) + "\n")
    assert main(["search", "simulate", "--uavs", "1", "--duration-min", "0.3", "--poc-map", str(path),
                 *FAST, "--json"]) == 0
    assert _json(capsys)["grid"] == [10, 10]


def test_compare_prints_a_table(capsys):
    assert main(["search", "compare", "--uavs", "1,2", "--runs", "1", "--duration-min", "0.5",
                 *SMALL_AREA, *FAST, "--json"]) == 0
    report = _json(capsys)
    assert set(report["profiles"]) == {"MPC x1", "MPC x2", "expanding-square S=400 m"}
    assert main(["search", "compare", "--uavs", "1", "--runs", "1", "--duration-min", "0.3",
                 *SMALL_AREA, *FAST]) == 0
    assert "t(50% POS)" in capsys.readouterr().out


@pytest.mark.parametrize("args, field", [
    (["search", "area", "--speed-mps", "0"], "--speed-mps"),
    (["search", "area", "--speed", "-3"], "--speed-mps"),
    (["search", "area", "--cell-m", "1e-3"], "--cell-m"),
    (["search", "area", "--sweep-width-m", "nan"], "--sweep-width-m"),
    (["search", "simulate", "--airspeed-min-mps", "0"], "--airspeed-min-mps"),
    (["search", "simulate", "--airspeed-max", "-5"], "--airspeed-max-mps"),
    (["search", "simulate", "--airspeed-min-mps", "20", "--airspeed-max-mps", "15"], "--airspeed-max-mps"),
    (["search", "simulate", "--roll-max-deg", "90"], "--roll-max-deg"),
    (["search", "simulate", "--wind", "9.9/45"], "--wind"),
    (["search", "simulate", "--wind", "15@0"], "--wind"),
    (["search", "simulate", "--wind-speed-mps", "15"], "--wind-speed-mps"),
    (["search", "simulate", "--separation-m", "nan"], "--separation-m"),
    (["search", "simulate", "--duration-min", "inf"], "--duration-min"),
    (["search", "simulate", "--minutes", "inf"], "--duration-min"),
    (["search", "simulate", "--seed", "-1"], "--seed"),
    (["search", "simulate", "--cell-m", "1000"], "--sensor-radius-m"),
    (["search", "pattern", "--kind", "sector", "--datum", "95,0", "--altitude-m", "100", "--out", "x.plan"], "--datum"),
    (["search", "pattern", "--kind", "expanding-square", "--spacing-m", "1e-3", *WHERE, "--out", "x.plan"], "--spacing-m"),
    (["search", "pattern", "--kind", "parallel", "--side-m", "1e9", *WHERE, "--out", "x.plan"], "--side-m"),
    (["search", "pattern", "--kind", "spiral", "--out", "x.plan"], "--kind"),
    (["search", "compare", "--uavs", "a,b"], "--uavs"),
    (["search", "compare", "--baseline", "zigzag"], "--baseline"),
    (["search", "simulate", "--lookahead-s", "-1"], "--lookahead-s"),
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
    assert len(err) == 1 and "--poc-map" in err[0] and ">= 0" in err[0]


def test_wind_from_is_where_it_comes_from(capsys):
    """--wind-from-deg 225 is the thesis's wind blowing to 45 deg (the old --wind 9.9@45)."""
    base = ["search", "simulate", "--uavs", "1", "--duration-min", "0.4", *SMALL_AREA, *FAST, "--json"]
    assert main([*base, "--wind-speed-mps", "9.9", "--wind-from-deg", "225"]) == 0
    new = _json(capsys)
    assert main([*base, "--wind", "9.9@45"]) == 0
    old = _json(capsys)
    assert main([*base, "--wind-speed-mps", "9.9", "--wind-from-deg", "45"]) == 0
    opposite = _json(capsys)
    assert new["pos_at_0.4min_runs"] == old["pos_at_0.4min_runs"]
    assert new["mean_airspeed_mps"] == old["mean_airspeed_mps"]
    assert opposite["mean_airspeed_mps"] != new["mean_airspeed_mps"]


def test_a_grid_too_large_is_refused_with_its_size(capsys):
    assert main(["search", "area", "--cell-m", "1e-3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--cell-m" in err[0] and "TiB" in err[0]


def test_outputs_into_a_file_or_below_one_are_refused(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for out in (blocker, blocker / "sub"):
        assert main(["search", "area", "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--out" in err[0]
    assert main(["search", "pattern", "--kind", "sector", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0]


def test_plan_writes_a_qgc_plan_kml_and_geojson_per_uav(capsys, tmp_path):
    from tests.search.test_export import check_qgc_plan

    out = tmp_path / "plans"
    assert main(["search", "plan", "--kind", "parallel", "--uavs", "3", *WHERE, "--spacing-m", "400",
                 "--side-m", "4800", "--out", str(out), "--json"]) == 0
    report = _json(capsys)
    assert report["altitude_m"] == 100 and report["datum_deg"] == [63.7, 9.0]
    lanes = []
    for k in range(3):
        plan = json.loads((out / f"uav{k}.plan").read_text())
        check_qgc_plan(plan)
        commands = [i["command"] for i in plan["mission"]["items"]]
        assert commands[0] == 22 and commands[-1] == 20 and set(commands[1:-1]) == {16}
        lanes.append(len(commands) - 2)
    assert sum(lanes) == 2 * 12  # 12 lanes of 400 m over 4800 m, two waypoints each
    geo = json.loads((out / "plans.geojson").read_text())
    assert sum(f["properties"]["kind"] == "plan" for f in geo["features"]) == 3
    assert (out / "plans.kml").read_text().count("<LineString>") == 3


def test_plan_from_one_mpc_mission_takes_off_at_the_loiter_exit(capsys, tmp_path):
    from tests.search.test_export import check_qgc_plan

    out = tmp_path / "mpc"
    assert main(["search", "plan", "--kind", "mpc", "--uavs", "2", *WHERE, *SMALL_AREA, *FAST,
                 "--duration-min", "0.5", "--out", str(out), "--json"]) == 0
    for k in range(2):
        plan = json.loads((out / f"uav{k}.plan").read_text())
        check_qgc_plan(plan)
        home = plan["mission"]["plannedHomePosition"]
        # the loiter exits lie south-east of the area, so of the datum
        assert home[0] < 63.7 and home[1] > 9.0
        fence = np.array(plan["geoFence"]["polygons"][0]["polygon"])
        assert fence[:, 0].min() < home[0] < fence[:, 0].max() and fence[:, 1].min() < home[1] < fence[:, 1].max()


def test_a_route_longer_than_the_endurance_is_refused_or_warned(capsys, tmp_path):
    args = ["search", "plan", "--kind", "expanding-square", *WHERE, "--side-m", "4800", "--sweep-width-m", "400",
            "--endurance-min", "30", "--out", str(tmp_path / "p")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "--endurance-min" in err and "km" in err and "longer than the endurance of 30 min" in err
    assert main(args + ["--allow-over-endurance"]) == 0
    assert "warning: UAV 0's route is" in capsys.readouterr().err
    # shared by four aircraft, each route fits
    assert main(args + ["--uavs", "4", "--force"]) == 0


@pytest.mark.parametrize("verb", [
    ["search", "pattern", "--kind", "sector", "--out", "{tmp}/x.plan"],
    ["search", "plan", "--kind", "sector", "--out", "{tmp}/p"],
])
@pytest.mark.parametrize("missing", ["--datum", "--altitude-m"])
def test_no_silent_datum_or_altitude(capsys, tmp_path, verb, missing):
    given = {"--datum": ["--datum", "63.7,9.0"], "--altitude-m": ["--altitude-m", "100"]}
    args = [a.replace("{tmp}", str(tmp_path)) for a in verb] + [*SMALL_AREA[:4], *FAST]
    for flag, value in given.items():
        if flag != missing:
            args += value
    if verb[1] == "pattern":
        args = [a for a in args if a not in SMALL_AREA[:4] + FAST]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert missing in err and "no default" in err


@pytest.mark.parametrize("missing", ["--datum", "--altitude-m"])
def test_simulate_writes_no_geographic_file_without_datum_and_altitude(capsys, tmp_path, missing):
    given = [a for a in WHERE if a not in (missing, {"--datum": "63.7,9.0", "--altitude-m": "100"}[missing])]
    out = tmp_path / "s"
    assert main(["search", "simulate", "--uavs", "1", "--duration-min", "0.2", *SMALL_AREA, *FAST, *given,
                 "--out", str(out)]) == 0
    assert "need --datum and --altitude-m" in capsys.readouterr().err
    geojson = ["mission.geojson"] if missing == "--altitude-m" else []
    runs = ["runs.csv", "runs.csv.journal.jsonl", "runs.csv.manifest.json"]  # the runs' table, journal, manifest
    assert sorted(p.name for p in out.iterdir()) == sorted(["map.png", "pos.csv", "pos.png", "summary.json",
                                                            *geojson, *runs])


def test_printed_figures_say_what_they_used(capsys, tmp_path):
    assert main(["search", "pattern", "--kind", "sector", *WHERE, "--out", str(tmp_path / "s.plan")]) == 0
    text = capsys.readouterr().out
    assert "datum 63.70000,9.00000 (--datum)" in text and "altitude 100 m above take-off (--altitude-m)" in text
    assert "sweep width 400 m (default: the thesis's IR camera at 276 m" in text
    assert main(["search", "pattern", "--kind", "sector", *WHERE, "--camera", "ir-640x480-7.5mm",
                 "--out", str(tmp_path / "c.plan")]) == 0
    assert "sweep width 145 m (--camera ir-640x480-7.5mm at --altitude-m 100)" in capsys.readouterr().out


def test_simulate_a_person_in_the_water_drifting(capsys):
    assert main(["search", "simulate", "--uavs", "1", "--duration-min", "0.3", *SMALL_AREA, *FAST,
                 "--target", "piw", "--current-speed-mps", "0.5", "--current-to-deg", "90", "--json"]) == 0
    report = _json(capsys)
    # 0.96 % of 9.9 m/s blowing to 45 deg, plus 0.5 m/s to the east
    leeway = 0.0096 * 9.9 / math.sqrt(2.0)
    assert report["drift_ne_mps"] == pytest.approx([leeway, 0.5 + leeway], abs=1e-12)
    assert main(["search", "simulate", "--target", "raft"]) == 2
    assert "--target" in capsys.readouterr().err


def test_lookahead_option_reaches_the_planner(capsys, tmp_path, monkeypatch):
    import seacam.cli.search as cli
    import seacam.search.experiment as experiment

    seen = []
    run_mpc, run_missions = experiment.run_mpc, cli.run_missions

    def spy_mpc(scenario, *args, **kwargs):
        seen.append(scenario.planner.lookahead_s)
        return run_mpc(scenario, *args, **kwargs)

    def spy_missions(scenario, *args, **kwargs):
        seen.append(scenario.planner.lookahead_s)
        return run_missions(scenario, *args, **kwargs)

    monkeypatch.setattr(experiment, "run_mpc", spy_mpc)
    monkeypatch.setattr(cli, "run_missions", spy_missions)
    assert main(["search", "plan", "--kind", "mpc", *WHERE, *SMALL_AREA, *FAST, "--duration-min", "0.05",
                 "--out", str(tmp_path / "p"), "--json", "--lookahead-s", "0"]) == 0
    assert main(["search", "simulate", "--uavs", "1", "--duration-min", "0.05", *SMALL_AREA, *FAST, "--json",
                 "--lookahead-s", "45"]) == 0
    assert seen == [0.0, 45.0]  # the default, 120 s, is PlannerConfig's
