"""Raw frames with a header file and a video as inputs of ``seacam thermal detect``, end
to end: the same objects as from the image files; a bad header exits 2 naming its field."""

import csv
import json

import cv2
import numpy as np
import pytest

from seacam.cli import main
from seacam.errors import BadInputError
from seacam.io.frames import collect_frames
from seacam.io.poses import POSE_COLUMNS
from seacam.io.raw import raw_header, write_raw
from seacam.io.tables import csv_text
from seacam.thermal.frames import load_thermal


def poses_named(path, names):
    rows = [[n, k / 9.0, 63.44 + k * 1e-5, 10.35, 200.0, 0.0, -90.0, 0.0] for k, n in enumerate(names)]
    path.write_text(csv_text(POSE_COLUMNS, rows))
    return path


def detections(out):
    with (out / "detections.csv").open() as stream:
        return [(r["frame"], round(float(r["u_px"])), round(float(r["v_px"]))) for r in csv.DictReader(stream)]


@pytest.mark.parametrize("order", ["little", "big"])
def test_raw_frames_round_trip_bit_for_bit(make_sequence, tmp_path, order):
    frames, _ = make_sequence(3, seed=7)
    write_raw(tmp_path / "clip.raw", frames, frame_rate_hz=9.0, byte_order=order)
    read = collect_frames([tmp_path / "clip.raw"])
    assert [f.name for f in read] == ["clip.raw#0", "clip.raw#1", "clip.raw#2"]
    assert read[2].time_s == pytest.approx(2 / 9.0)
    for frame, original in zip(read, frames):
        image = load_thermal(frame)
        assert image.dtype == np.uint16 and np.array_equal(image, original)


def test_raw_and_image_files_give_the_same_detections(make_sequence, write_frames, tmp_path, capsys):
    frames, _ = make_sequence(8, seed=8)
    paths, poses = write_frames(tmp_path / "png", frames)
    write_raw(tmp_path / "clip.raw", frames)
    raw_poses = poses_named(tmp_path / "raw-poses.csv", [f"clip.raw#{k}" for k in range(len(frames))])
    for inputs, table, out in (([str(p) for p in paths], poses, tmp_path / "a"),
                               ([str(tmp_path / "clip.raw")], raw_poses, tmp_path / "b")):
        assert main(["thermal", "detect", *inputs, "--poses", str(table), "--camera", "flir-tau2-19mm",
                     "--out", str(out)]) == 0
    a, b = detections(tmp_path / "a"), detections(tmp_path / "b")
    assert len(a) >= 3 * 7 and [x[1:] for x in a] == [x[1:] for x in b]


def test_a_video_is_detected_frame_by_frame(make_sequence, tmp_path):
    frames, boxes = make_sequence(10, seed=9)
    low, high = min(f.min() for f in frames), max(f.max() for f in frames)
    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 9.0, (640, 512), isColor=False)
    for f in frames:
        writer.write(((f.astype(float) - low) * 255.0 / (high - low)).round().astype(np.uint8))
    writer.release()
    poses = poses_named(tmp_path / "poses.csv", [f"clip.avi#{k}" for k in range(len(frames))])
    out = tmp_path / "det"
    assert main(["thermal", "detect", str(path), "--poses", str(poses), "--camera", "flir-tau2-19mm",
                 "--out", str(out)]) == 0
    found = detections(out)
    for k in range(1, len(frames)):
        here = [(u, v) for name, u, v in found if name == f"clip.avi#{k}"]
        for u0, v0, u1, v1 in boxes[k]:  # every object, in every frame after the first
            assert any(u0 - 2 <= u <= u1 + 2 and v0 - 2 <= v <= v1 + 2 for u, v in here)


def test_bad_raw_headers_are_refused_naming_the_field(make_sequence, tmp_path, capsys):
    frames, _ = make_sequence(2, seed=10)
    path = tmp_path / "clip.raw"
    write_raw(path, frames)
    header = json.loads(path.with_suffix(".json").read_text())
    for field, value in (("dtype", "float32"), ("frames", 3), ("width", 0), ("byte_order", "middle")):
        path.with_suffix(".json").write_text(json.dumps({**header, field: value}))
        with pytest.raises(BadInputError) as error:
            raw_header(path)
        assert error.value.field == field
    path.with_suffix(".json").write_text(json.dumps({k: v for k, v in header.items() if k != "frames"}))
    assert raw_header(path)["frames"] == 2  # from the file's size
    path.with_suffix(".json").unlink()
    assert main(["thermal", "detect", str(path), "--poses", str(tmp_path / "p.csv"), "--camera", "flir-tau2-19mm",
                 "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "clip.json" in err and "Traceback" not in err
