"""End-to-end tests of `seacam camera ...` through the real command line entry point."""

import csv
import json

import numpy as np
import pytest

from seacam.cli import main
from seacam.geometry import Camera, camera_attitude, load_camera


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.startswith("seacam ")


def test_show_json(capsys):
    code, out, _ = run(capsys, "camera", "show", "--camera", "flir-tau2-19mm", "--json")
    info = json.loads(out)
    assert code == 0 and round(info["hfov_deg"]) == 32 and info["width_px"] == 640


def test_footprint_json_at_200_m(capsys):
    code, out, _ = run(capsys, "camera", "footprint", "--camera", "flir-tau2-19mm", "--altitude-m", "200", "--json")
    report = json.loads(out)
    assert code == 0
    assert report["centre_pixel_across_m"] == pytest.approx(0.179, abs=0.0005)
    assert set(report["targets_at_centre"]) == {"buoy", "human_head", "pallet", "boat"}


def test_footprint_looking_at_the_sky_has_no_centre_resolution(capsys):
    code, out, _ = run(capsys, "camera", "footprint", "--camera", "dji-fc350", "--altitude-m", "100", "--pitch-deg", "10", "--json")
    report = json.loads(out)
    assert code == 0 and report["image_centre_on_sea"] is False and "targets_at_centre" not in report


@pytest.mark.parametrize(
    "argv, field",
    [
        (["camera", "footprint", "--camera", "nope", "--altitude-m", "100"], "--camera"),
        (["camera", "footprint", "--camera", "dji-fc350", "--altitude-m", "-5"], "--altitude-m"),
        (["camera", "footprint", "--camera", "dji-fc350", "--altitude-m", "1e308"], "--altitude-m"),
        (["camera", "footprint", "--camera", "dji-fc350", "--altitude", "-5"], "--altitude"),
        (["camera", "footprint", "--camera", "dji-fc350", "--altitude-m", "100", "--pitch-deg", "-91"], "--pitch-deg"),
        (["camera", "footprint", "--camera", "dji-fc350", "--altitude-m", "100", "--pitch-deg", "nan"], "--pitch-deg"),
        (["camera", "footprint", "--camera", "dji-fc350"], "--altitude-m"),
        (["camera", "locate", "--camera", "dji-fc350", "--position", "63,10", "--attitude-deg", "0,-30,0", "--pixel", "1,2"], "--position"),
        (["camera", "locate", "--camera", "dji-fc350", "--position", "63,10,-3", "--attitude-deg", "0,-30,0", "--pixel", "1,2"], "--position altitude"),
        (["camera", "locate", "--camera", "dji-fc350", "--position", "63,10,50", "--attitude-deg", "0,-130,0", "--pixel", "1,2"], "--attitude-deg pitch"),
        (["camera", "locate", "--camera", "dji-fc350", "--position", "63,10,50", "--camera-attitude-deg", "0,-130,0", "--pixel", "1,2"], "--camera-attitude-deg pitch"),
        (["camera", "locate", "--camera", "dji-fc350", "--position", "63,10,50", "--camera-attitude-deg", "0,-30,0", "--attitude-deg", "0,-30,0", "--pixel", "1,2"], "--camera-attitude-deg"),
        (["camera", "project", "--camera", "dji-fc350", "--position", "63,10,50", "--camera-attitude-deg", "0,-30,0", "--point", "63,400,0"], "--point longitude"),
        (["camera", "locate", "--camera", "dji-fc350", "--position", "63,10,50", "--pixel", "1,2"], "--camera-attitude-deg"),
        (["camera", "project", "--camera", "dji-fc350", "--position", "63,10,50", "--attitude-deg", "0,-30,0", "--point", "a,b,c"], "--point"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, field):
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and field in err and "Traceback" not in err


def test_locate_and_project_agree(capsys, tmp_path):
    pose = ["--camera", "dji-fc350", "--position", "63.4,10.4,65", "--camera-attitude-deg", "1.5,-20,45"]
    code, out, _ = run(capsys, "camera", "locate", *pose, "--pixel", "1000,1500", "--pixel", "1920,0", "--json")
    assert code == 0
    rows = json.loads(out)
    assert rows[0]["status"] == "ok" and rows[1]["status"] == "above horizon" and rows[1]["lat_deg"] is None
    point = f"{rows[0]['lat_deg']},{rows[0]['lon_deg']},0"
    code, out, _ = run(capsys, "camera", "project", *pose, "--point", point, "--point", "63.3,10.4,0", "--json")
    projected = json.loads(out)
    assert projected[0]["u_px"] == pytest.approx(1000, abs=1e-3) and projected[0]["v_px"] == pytest.approx(1500, abs=1e-3)
    assert projected[1]["status"] == "behind camera"


def test_locate_csv_in_and_out_never_overwrites(capsys, tmp_path):
    pixels = tmp_path / "pixels.csv"
    pixels.write_text("u_px,v_px\n100,1500\n3000,2000\n")
    out = tmp_path / "where.csv"
    pose = ["--camera", "dji-fc350", "--position", "63.4,10.4,65", "--camera-attitude-deg", "0,-20,45"]
    assert run(capsys, "camera", "locate", *pose, "--pixels", str(pixels), "--out", str(out))[0] == 0
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 2 and float(rows[0]["ground_distance_m"]) > 0
    code, _, err = run(capsys, "camera", "locate", *pose, "--pixels", str(pixels), "--out", str(out))
    assert code == 2 and "--force" in err
    assert run(capsys, "camera", "locate", *pose, "--pixels", str(pixels), "--out", str(out), "--force")[0] == 0
    bad = tmp_path / "bad.csv"
    bad.write_text("u_px,v_px\n100,abc\n")
    code, _, err = run(capsys, "camera", "locate", *pose, "--pixels", str(bad))
    assert code == 2 and "bad.csv:2" in err and "v_px" in err


def test_old_spellings_are_hidden_aliases_with_their_old_order(capsys):
    new = ["--camera", "dji-fc350", "--position", "63.4,10.4,65", "--camera-attitude-deg", "3,-20,45", "--pixel", "900,1300", "--json"]
    old = ["--camera", "dji-fc350", "--position", "63.4,10.4,65", "--attitude-deg", "45,-20,3", "--pixel", "900,1300", "--json"]
    a = json.loads(run(capsys, "camera", "locate", *new)[1])
    b = json.loads(run(capsys, "camera", "locate", *old)[1])
    assert a[0]["lat_deg"] == b[0]["lat_deg"] and a[0]["lon_deg"] == b[0]["lon_deg"]
    # roll must matter: the new order read as the old one would put the pixel elsewhere
    c = json.loads(run(capsys, "camera", "locate", *new[:5], "45,-20,3", *new[6:])[1])
    assert abs(c[0]["lat_deg"] - a[0]["lat_deg"]) > 1e-4
    positional = json.loads(run(capsys, "camera", "footprint", "flir-tau2-19mm", "--altitude", "200", "--json")[1])
    flagged = json.loads(run(capsys, "camera", "footprint", "--camera", "flir-tau2-19mm", "--altitude-m", "200", "--json")[1])
    assert positional == flagged
    from seacam.cli.main import command_tree

    params = {p.opts[0]: p for p in command_tree().commands["camera"].commands["footprint"].params if p.opts}
    assert "--altitude" not in params and not params["--altitude-m"].hidden
    assert "mean sea level" in params["--altitude-m"].help


def test_an_upside_down_camera_says_which_edge_is_above_the_horizon(capsys):
    code, out, _ = run(capsys, "camera", "footprint", "--camera", "dji-fc350", "--altitude-m", "100",
                       "--pitch-deg", "0", "--roll-deg", "180")
    assert code == 0 and "bottom above the horizon, top " in out and " m wide" in out and "nan" not in out


def test_camera_list_names_every_built_in_camera(capsys):
    from seacam.geometry import camera_names

    code, out, _ = run(capsys, "camera", "list", "--json")
    rows = json.loads(out)
    assert code == 0 and [r["name"] for r in rows] == camera_names()
    tau2 = next(r for r in rows if r["name"] == "flir-tau2-19mm")
    assert tau2["width_px"] == 640 and round(tau2["hfov_deg"]) == 32


def test_plot_without_suffix_is_a_png_protected_by_force(capsys, tmp_path):
    base = ["camera", "footprint", "--camera", "flir-tau2-19mm", "--altitude-m", "200", "--plot", str(tmp_path / "fp")]
    assert run(capsys, *base)[0] == 0
    assert (tmp_path / "fp.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, _, err = run(capsys, *base)
    assert code == 2 and "--plot" in err and "fp.png exists" in err
    assert run(capsys, *base, "--force")[0] == 0


def test_project_outside_image(capsys):
    pose = ["--camera", "dji-fc350", "--position", "63.4,10.4,65", "--camera-attitude-deg", "0,-20,0"]
    code, out, _ = run(capsys, "camera", "project", *pose, "--point", "63.4,10.41,0", "--json")
    assert json.loads(out)[0]["status"] == "outside image"


def test_body_attitude_and_mount_give_the_same_pixel(capsys):
    camera_pose = ["--camera", "dji-fc350", "--position", "63.4,10.4,65", "--camera-attitude-deg", "0,-40,30"]
    body_pose = ["--camera", "dji-fc350", "--position", "63.4,10.4,65", "--body-attitude-deg", "0,0,30", "--mount-deg", "0,-40,0"]
    a = json.loads(run(capsys, "camera", "locate", *camera_pose, "--pixel", "500,900", "--json")[1])
    b = json.loads(run(capsys, "camera", "locate", *body_pose, "--pixel", "500,900", "--json")[1])
    assert a[0]["lat_deg"] == pytest.approx(b[0]["lat_deg"], abs=1e-12)


def write_gcps(path, camera, rng, n):
    pixels = rng.uniform([200, 900], [3600, 2100], (n, 2))
    points = camera.back_project_sea(pixels)
    lat, lon, h = camera.frame.ned_to_geodetic(points)
    observed = camera.project_geodetic(lat, lon, h)
    lines = ["lat_deg,lon_deg,alt_m,u_px,v_px"] + [
        f"{a:.12f},{o:.12f},{z:.6f},{u:.6f},{v:.6f}" for a, o, z, (u, v) in zip(lat, lon, h, observed)
    ]
    path.write_text("\n".join(lines) + "\n")


def test_resect_recovers_the_attitude(capsys, tmp_path, rng):
    truth = Camera.from_pose(load_camera("dji-fc350"), 63.4, 10.4, 90.0, camera_attitude(77.0, -30.0, 2.0))
    gcps = tmp_path / "gcps.csv"
    write_gcps(gcps, truth, rng, 8)
    code, out, _ = run(capsys, "camera", "resect", "--camera", "dji-fc350", "--position", "63.4,10.4,90", "--gcps", str(gcps), "--json")
    report = json.loads(out)
    assert code == 0 and report["rmse_px"] < 1e-3
    assert np.allclose([report["yaw_deg"], report["pitch_deg"], report["roll_deg"]], [77.0, -30.0, 2.0], atol=1e-5)
    code, out, _ = run(capsys, "camera", "resect", "--camera", "dji-fc350", "--position", "63.4,10.4,90", "--gcps", str(gcps), "--fit", "focal,k1")
    assert code == 0 and "fx_px" in out and "RMSE" in out


def test_resect_needs_three_gcps(capsys, tmp_path, rng):
    truth = Camera.from_pose(load_camera("dji-fc350"), 63.4, 10.4, 90.0, camera_attitude(77.0, -30.0, 2.0))
    gcps = tmp_path / "gcps.csv"
    write_gcps(gcps, truth, rng, 2)
    code, _, err = run(capsys, "camera", "resect", "--camera", "dji-fc350", "--position", "63.4,10.4,90", "--gcps", str(gcps))
    assert code == 2 and "at least 3" in err
    code, _, err = run(capsys, "camera", "resect", "--camera", "dji-fc350", "--position", "63.4,10.4,90", "--gcps", str(gcps), "--fit", "zoom")
    assert code == 2 and "zoom" in err
