"""``seacam thermal``: end to end on a synthetic sequence, and bad input exits 2 in one line."""

import json
import math

import numpy as np

from seacam.cli import main
from seacam.geometry.cameras import load_camera


def test_detect_chips_train_evaluate_run_end_to_end(make_sequence, write_frames, tmp_path, capsys):
    frames, _ = make_sequence(12, seed=5)
    paths, poses = write_frames(tmp_path / "frames", frames)
    # one frame inside the run is corrupt (its pixel data, not its header): reported, skipped
    data = bytearray(paths[6].read_bytes())
    data[200:400] = bytes(200)
    paths[6].write_bytes(bytes(data))
    out = tmp_path / "det"
    assert main(["thermal", "detect", *map(str, paths), "--poses", str(poses), "--camera", "flir-tau2-19mm",
                 "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["frames_skipped"] == 1 and summary["skipped"][0]["frame"] == "f0006.png"
    rows = (out / "detections.csv").read_text().splitlines()
    assert len(rows) - 1 >= 3 * 10  # three objects in (nearly) every good frame
    ds = tmp_path / "ds"
    assert main(["thermal", "chips", *map(str, paths), "--poses", str(poses), "--camera", "flir-tau2-19mm",
                 "--out", str(ds), "--input-px", "24"]) == 0
    labels = (ds / "labels.csv").read_text().splitlines()
    assert {line.split(",")[1] for line in labels[1:]} >= {"pallet", "person-or-buoy"}
    model = tmp_path / "model"
    assert main(["thermal", "train", str(ds), "--out", str(model), "--max-epochs", "5", "--patience", "3",
                 "--lr-patience", "2", "--learning-rate", "0.002"]) == 0
    assert (model / "model.onnx").is_file() and (model / "model.json").is_file()
    settings = json.loads((model / "model.json").read_text())["settings"]
    assert settings["lr_patience"] == 2 and settings["learning_rate"] == 0.002  # reach training
    capsys.readouterr()
    assert main(["thermal", "evaluate", str(model), str(ds), "--json", "--onnx"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert 0.0 <= result["accuracy"] <= 1.0 and np.sum(result["confusion"]) == len(labels) - 1
    run = tmp_path / "run"
    assert main(["thermal", "run", *map(str, paths), "--model", str(model), "--poses", str(poses),
                 "--out", str(run), "--person-alert", "0.01"]) == 0
    tracks = json.loads((run / "tracks.geojson").read_text())["features"]
    # three objects drifting through, tracked by their position on the sea
    assert 3 <= len(tracks) <= 5
    assert all(set(t["properties"]["probabilities"]) == {"boat", "pallet", "person-or-buoy"} for t in tracks)
    assert (run / "alerts.csv").is_file() and len(list((run / "annotated").glob("*.png"))) == 11


def test_bad_inputs_exit_2_naming_the_problem(make_sequence, write_frames, tmp_path, capsys):
    frames, _ = make_sequence(3, seed=6)
    paths, poses = write_frames(tmp_path / "frames", frames)
    not_an_image = tmp_path / "frames" / "f0009.png"
    not_an_image.write_bytes(b"not a png at all")
    assert main(["thermal", "detect", str(not_an_image), "--poses", str(poses), "--camera", "flir-tau2-19mm",
                 "--out", str(tmp_path / "a")]) == 2
    assert "f0009.png" in capsys.readouterr().err
    short = tmp_path / "short.csv"
    short.write_text("\n".join(poses.read_text().splitlines()[:2]) + "\n")  # the first frame only
    assert main(["thermal", "detect", *map(str, paths), "--poses", str(short), "--camera", "flir-tau2-19mm",
                 "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "--poses" in err and "f0001.png" in err and "Traceback" not in err
    ds = tmp_path / "ds"
    assert main(["thermal", "chips", *map(str, paths), "--poses", str(poses), "--camera", "flir-tau2-19mm",
                 "--out", str(ds), "--input-px", "auto"]) == 0
    # auto: the side at which a chip's pixel is the frame centre's ground pixel, at nadir
    # altitude / focal length in pixels (200 m, the Tau2's 19 mm), over the default 9 + 2 x 1 m
    pixel_m = 200.0 / load_camera("flir-tau2-19mm").intrinsics.fx
    assert json.loads((ds / "dataset.json").read_text())["input_px"] == math.ceil(11.0 / pixel_m) == 62
    (ds / "corrections.csv").write_text("chip,label\nno_such_chip,boat\n")
    assert main(["thermal", "train", str(ds), "--out", str(tmp_path / "m")]) == 2
    assert "no_such_chip" in capsys.readouterr().err
    (ds / "corrections.csv").unlink()
    with (ds / "labels.csv").open("a") as stream:
        stream.write("ghost_chip,boat,boat,5.0,f0000.png,1,1,63.44,10.35,200,0\n")
    assert main(["thermal", "train", str(ds), "--out", str(tmp_path / "m")]) == 2
    assert "ghost_chip" in capsys.readouterr().err
