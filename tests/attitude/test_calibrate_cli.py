"""``seacam attitude calibrate`` end to end on a rendered pan-tilt sweep of the Tromso DEM."""

from __future__ import annotations

import json
from dataclasses import replace

import cv2
import numpy as np
import pytest

from seacam.attitude.calibration import ptu_from_camera
from seacam.terrain import read_dsm
from seacam.cli import main
from seacam.geometry import camera_attitude, load_camera, parse_camera
from seacam.geometry.camera import Camera
from seacam.sim.sensor import SensorModel
from seacam.sim.skyline import SkylineRenderer, SkylineScene

LAT, LON, ALT = 69.5919, 18.8214, 100.0
CAMERA_TOML = ('name = "test 1200x800 10 mm"\nwidth_px = 1200\nheight_px = 800\n'
               'pixel_pitch_um = 3.45\nfocal_length_mm = 10.0\n')
RTOL_FOCAL = 2e-3      # 1200 x 800 px images with noise and blur
ATOL_MOUNT_DEG = 0.03


@pytest.fixture(scope="module")
def rendered_sweep(real_data, tmp_path_factory):
    folder = tmp_path_factory.mktemp("calibrate")
    (folder / "camera.toml").write_text(CAMERA_TOML)
    spec = parse_camera(CAMERA_TOML)
    k = spec.intrinsics
    true_spec = replace(spec, intrinsics=replace(k, fx=k.fx * 0.98, fy=k.fy * 0.985))
    mount = camera_attitude(195.0, 0.5, 0.3)
    renderer = SkylineRenderer(read_dsm(real_data("dem", "N69E018.hgt")), SkylineScene())
    lines = ["file,pan_deg,tilt_deg"]
    images = []
    for i, (pan, tilt) in enumerate([(0, 0), (6, 0), (12, 0), (0, 3), (6, 3), (12, 3), (0, -2), (12, -2)]):
        camera = Camera.from_pose(true_spec, LAT, LON, ALT, mount * ptu_from_camera(pan, tilt))
        photo = renderer.render(camera, SensorModel(), np.random.default_rng(i))
        path = folder / f"sweep{i}.png"
        cv2.imwrite(str(path), photo.image)
        images.append(path)
        lines.append(f"{path.name},{pan},{tilt}")
    (folder / "sweep.csv").write_text("\n".join(lines) + "\n")
    return folder, images, true_spec


def test_calibrate_end_to_end(real_data, rendered_sweep, capsys):
    folder, images, true_spec = rendered_sweep
    out = folder / "calibrated.toml"
    args = ["attitude", "calibrate", *map(str, images), "--dsm", str(real_data("dem", "N69E018.hgt")),
            "--camera", str(folder / "camera.toml"), "--position", f"{LAT},{LON},{ALT}",
            "--sweep", str(folder / "sweep.csv"), "--out", str(out), "--method", "threshold", "--json"]
    code = main(args)
    captured = capsys.readouterr()
    assert code == 0, captured.err
    report = json.loads(captured.out)
    assert report["fx_px"] == pytest.approx(true_spec.intrinsics.fx, rel=RTOL_FOCAL)
    assert report["fy_px"] == pytest.approx(true_spec.intrinsics.fy, rel=RTOL_FOCAL)
    assert report["mount_yaw_deg"] == pytest.approx(195.0, abs=ATOL_MOUNT_DEG)
    assert report["mount_pitch_deg"] == pytest.approx(0.5, abs=ATOL_MOUNT_DEG)
    assert report["mount_roll_deg"] == pytest.approx(0.3, abs=ATOL_MOUNT_DEG)
    assert report["residual_px"] < report["initial_residual_px"]
    fitted = load_camera(out)
    assert fitted.intrinsics.fx == pytest.approx(report["fx_px"], rel=1e-6)
    assert json.loads((folder / "calibrated.json").read_text())["n_images"] == 8
    # Outputs are never overwritten without --force.
    assert main(args) == 2
    assert "exists" in capsys.readouterr().err


def test_calibrate_sweep_without_the_image(real_data, rendered_sweep, capsys):
    folder, images, _ = rendered_sweep
    (folder / "short.csv").write_text("file,pan_deg,tilt_deg\nsweep0.png,0,0\n")
    code = main(["attitude", "calibrate", *map(str, images[:2]), "--dsm",
                 str(real_data("dem", "N69E018.hgt")), "--camera", str(folder / "camera.toml"),
                 "--position", f"{LAT},{LON},{ALT}", "--sweep", str(folder / "short.csv"),
                 "--out", str(folder / "x.toml")])
    assert code == 2
    assert "sweep1.png" in capsys.readouterr().err


def test_calibrate_resumes_its_skyline_detection(real_data, rendered_sweep, capsys):
    """A run stopped before the fit (no TOML yet) keeps its detected skylines: the rerun
    detects only the missing images and fits exactly what a whole run fits; a rerun under
    another --method is refused, naming it."""
    folder, images, _ = rendered_sweep
    base = ["attitude", "calibrate", "--dsm", str(real_data("dem", "N69E018.hgt")),
            "--camera", str(folder / "camera.toml"), "--position", f"{LAT},{LON},{ALT}",
            "--sweep", str(folder / "sweep.csv"), "--method", "threshold", "--json"]
    whole, part = folder / "whole.toml", folder / "part.toml"
    assert main(base + [*map(str, images), "--out", str(whole)]) == 0
    reference = json.loads(capsys.readouterr().out)
    assert main(base + [*map(str, images[:3]), "--out", str(part)]) == 0
    capsys.readouterr()
    part.unlink()
    part.with_suffix(".json").unlink()
    journal = folder / "part_skylines.csv.journal.jsonl"
    assert journal.read_text().count("\n") == 3
    assert main(base + [*map(str, images), "--out", str(part)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert journal.read_text().count("\n") == 8
    for key in ("fx_px", "fy_px", "mount_yaw_deg", "mount_pitch_deg", "mount_roll_deg", "residual_px"):
        assert report[key] == reference[key]
    part.unlink()
    part.with_suffix(".json").unlink()
    assert main(base[:-3] + ["--method", "sea", *map(str, images), "--out", str(part)]) == 2
    assert "--method" in capsys.readouterr().err
