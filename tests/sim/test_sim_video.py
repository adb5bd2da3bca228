"""Video out and the per-frame video compression model (MJPEG: a JPEG per frame)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from seacam.cli import main
from seacam.errors import BadInputError
from seacam.sim.render import SceneRenderer
from seacam.sim.scene_file import parse_scene

SCENE = """
name = "v"
frames = 2
seed = 4
[camera]
name = "flir-tau2-19mm"
render = "{kind}"
{compression}
[path]
altitude_m = 60.0
camera_attitude_deg = [0.0, -20.0, 0.0]
[sea]
wind_speed_mps = 7.0
[sky]
cloud_fraction = 0.4
[[objects]]
class = "boat"
north_m = 150.0
east_m = 0.0
"""


def scene(kind="visible", quality=None):
    compression = "" if quality is None else f"compression = {{codec = 'mjpeg', quality = {quality}}}"
    return parse_scene(SCENE.format(kind=kind, compression=compression))


def psnr(a, b, peak):
    error = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return 10.0 * np.log10(peak**2 / error)


@pytest.mark.parametrize("kind", ["visible", "thermal"])
def test_compression_error_is_bounded_and_falls_with_quality(kind):
    raw = SceneRenderer(scene(kind)).render(0).image
    peak = 255.0 if kind == "visible" else float(raw.max()) - float(raw.min())  # the display's span
    values = []
    for quality in (10, 50, 95):
        frame = SceneRenderer(scene(kind, quality)).render(0).image
        assert frame.dtype == raw.dtype and frame.shape == raw.shape
        assert not np.array_equal(frame, raw)  # the encoder changed it
        values.append(psnr(frame, raw, peak))
    assert values[0] < values[1] < values[2]
    # bounded: at quality 10 the error is a few grey levels (measured 32 dB visible, 39 dB
    # thermal), at 95 about one (42 dB, 53 dB)
    assert values[0] > 25.0 and values[2] > 40.0


def test_compressed_frames_are_the_same_bytes_for_the_same_seed():
    a = SceneRenderer(scene("visible", 30), seed=9).render(1).image
    b = SceneRenderer(scene("visible", 30), seed=9).render(1).image
    c = SceneRenderer(scene("visible", 30), seed=10).render(1).image
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_compressed_visible_frame_has_jpeg_block_edges():
    # JPEG codes 8 x 8 blocks independently: the steps between columns 8k-1 and 8k are
    # larger than between other neighbours; in the raw frame they are not
    def block_ratio(image):
        grey = image.astype(np.float64).mean(axis=2)
        steps = np.abs(np.diff(grey, axis=1)).mean(axis=0)
        at_edges = steps[7::8].mean()
        inside = np.delete(steps, np.arange(7, len(steps), 8)).mean()
        return at_edges / inside
    raw = SceneRenderer(scene("visible")).render(0).image
    low = SceneRenderer(scene("visible", 10)).render(0).image
    assert block_ratio(raw) < 1.1 < block_ratio(low)


def test_bad_compression_fields_are_named():
    with pytest.raises(BadInputError, match=r"camera\.compression\.quality"):
        scene("visible", 0)
    with pytest.raises(BadInputError, match=r"camera\.compression\.codec"):
        parse_scene(SCENE.format(kind="visible", compression="compression = {codec = 'h265'}"))


@pytest.mark.parametrize("kind", ["visible", "thermal"])
def test_render_video_holds_every_frame_as_8_bit(tmp_path, kind):
    path = tmp_path / "v.toml"
    path.write_text(SCENE.format(kind=kind, compression=""))
    video = tmp_path / "v.mp4"
    assert main(["sim", "render", str(path), "--out", str(tmp_path / "o"), "--video", str(video)]) == 0
    capture = cv2.VideoCapture(str(video))
    frames = []
    while True:
        ok, image = capture.read()
        if not ok:
            break
        frames.append(image)
    capture.release()
    assert len(frames) == 2 and frames[0].dtype == np.uint8 and frames[0].shape[:2] == (512, 640)
    first = cv2.imread(str(tmp_path / "o" / "frame_000000.png"), cv2.IMREAD_UNCHANGED)
    if kind == "visible":
        reference = first
    else:  # the display mapping: 0.5-99.5 % of the first frame -> 0-255
        low, high = np.percentile(first, [0.5, 99.5])
        reference = cv2.cvtColor(np.clip((first - low) / (high - low) * 255, 0, 255).astype(np.uint8),
                                 cv2.COLOR_GRAY2BGR)
    assert psnr(frames[0], reference, 255.0) > 25.0  # the video shows the frame (mp4v is lossy)
    assert main(["sim", "render", str(path), "--out", str(tmp_path / "o"), "--video", str(video)]) == 2
