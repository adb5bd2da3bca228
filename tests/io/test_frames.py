"""Frames from the command line's inputs: images, folders in name order, videos with times;
truncated and header-bomb images refused by name."""

import struct
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest

from seacam.errors import BadInputError
from seacam.io.frames import check_image_file, collect_frames


def grey(path: Path, value: int, size=(32, 24)) -> Path:
    cv2.imwrite(str(path), np.full((size[1], size[0]), value, np.uint8))
    return path


def test_a_folder_gives_its_images_in_name_order(tmp_path):
    for name, value in (("b.png", 3), ("a10.png", 1), ("a2.jpg", 2)):
        grey(tmp_path / name, value * 50)
    (tmp_path / "notes.txt").write_text("not an image")
    frames = collect_frames([tmp_path])
    assert [f.name for f in frames] == ["a10.png", "a2.jpg", "b.png"]  # plain, not natural, order
    assert [round(float(f.load().mean())) for f in frames] == [50, 100, 150]
    assert all(f.time_s is None for f in frames)


def test_inputs_keep_their_order(tmp_path):
    grey(tmp_path / "z.png", 10)
    grey(tmp_path / "a.png", 20)
    assert [f.name for f in collect_frames([tmp_path / "z.png", tmp_path / "a.png"])] == ["z.png", "a.png"]


def test_a_video_gives_its_frames_with_times(tmp_path):
    path = tmp_path / "flight.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (64, 48))
    for i in range(7):
        writer.write(np.full((48, 64, 3), 30 * i, np.uint8))
    writer.release()
    frames = collect_frames([path])
    assert [f.name for f in frames] == [f"flight.avi#{i}" for i in range(7)]
    assert [f.time_s for f in frames] == pytest.approx([i / 25.0 for i in range(7)], abs=1e-9)
    assert frames[4].load().mean() == pytest.approx(120, abs=3)  # MJPG is lossy
    assert frames[0].load().mean() == pytest.approx(0, abs=3)


def test_a_truncated_jpeg_is_refused_with_its_name(tmp_path):
    rng = np.random.default_rng(5)
    whole = tmp_path / "whole.jpg"
    cv2.imwrite(str(whole), rng.integers(0, 255, (240, 320, 3), dtype=np.uint8))
    data = whole.read_bytes()
    (tmp_path / "cut.jpg").write_bytes(data[: len(data) // 2])
    assert check_image_file(whole) == (320, 240)
    with pytest.raises(BadInputError) as caught:
        collect_frames([tmp_path / "cut.jpg"])
    assert "truncated" in caught.value.problem and caught.value.where.endswith("cut.jpg")
    # what the check prevents: OpenCV decodes the half file as a whole image, grey below the cut
    assert cv2.imread(str(tmp_path / "cut.jpg")) is not None


def test_a_truncated_png_is_refused(tmp_path):
    data = grey(tmp_path / "whole.png", 7, (200, 100)).read_bytes()
    (tmp_path / "cut.png").write_bytes(data[:-20])
    with pytest.raises(BadInputError, match="truncated"):
        collect_frames([tmp_path / "cut.png"])


def png_chunk(kind: bytes, payload: bytes) -> bytes:
    return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))


def test_a_header_claiming_100000_by_100000_px_is_refused_before_decoding(tmp_path):
    header = struct.pack(">IIBBBBB", 100000, 100000, 8, 0, 0, 0, 0)
    bomb = b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", header) + png_chunk(b"IDAT", zlib.compress(b"\x00" * 64)) \
        + png_chunk(b"IEND", b"")
    (tmp_path / "bomb.png").write_bytes(bomb)
    with pytest.raises(BadInputError) as caught:
        collect_frames([tmp_path])
    assert "pixels" in caught.value.problem and caught.value.where.endswith("bomb.png")


def test_unreadable_inputs_are_named(tmp_path):
    (tmp_path / "junk.jpg").write_bytes(b"\x00" * 64)
    with pytest.raises(BadInputError) as caught:
        collect_frames([tmp_path / "junk.jpg"])
    assert caught.value.where.endswith("junk.jpg")
    with pytest.raises(BadInputError, match="no such file"):
        collect_frames([tmp_path / "missing.png"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(BadInputError, match="no images"):
        collect_frames([tmp_path / "empty"])
    (tmp_path / "junk.avi").write_bytes(b"\x00" * 64)
    with pytest.raises(BadInputError, match="video"):
        collect_frames([tmp_path / "junk.avi"])


def test_a_videos_frames_find_their_poses_on_the_logs_clock(tmp_path):
    """Frames timed from the video's start, a pose table on a log's clock 100 s later: with
    the offset each frame gets the pose at its own moment (altitude linear in time)."""
    from seacam.io.poses import Pose, PoseTable

    path = tmp_path / "v.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (32, 24))
    for _ in range(5):
        writer.write(np.zeros((24, 32, 3), np.uint8))
    writer.release()
    table = PoseTable((Pose("", 100.0, 63, 10, 100.0, (0, -90, 0)), Pose("", 101.0, 63, 10, 110.0, (0, -90, 0))))
    poses = [table.for_frame(f.name, f.time_s, time_offset_s=100.0) for f in collect_frames([path])]
    assert [p.alt_m for p in poses] == pytest.approx([100.0, 101.0, 102.0, 103.0, 104.0], abs=1e-9)
    assert poses[3].name == "v.avi#3"
    with pytest.raises(BadInputError, match="outside"):
        table.for_frame("v.avi#0", 0.0)  # without the offset: before the log, refused


def test_images_find_their_poses_by_name(tmp_path):
    from seacam.io.poses import Pose, PoseTable

    grey(tmp_path / "a.png", 1)
    table = PoseTable((Pose("a.png", None, 63, 10, 100.0, (0, -90, 0)),))
    assert table.for_frame(collect_frames([tmp_path])[0].name).alt_m == 100.0
    with pytest.raises(BadInputError, match="not in the pose table"):
        table.for_frame("b.png")
