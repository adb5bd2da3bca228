"""The visible frame's stages around its kernel: the camera posed once (the motion path and
the rolling shutter's row shifts take the frame's own camera as mid-exposure, and are what
posing it again gives); the tone curve in one pass, bit for bit the clip and square root
it replaced."""

from __future__ import annotations

import numpy as np

from seacam.sim import visible
from seacam.sim.frame import motion_path_px
from seacam.sim.render import SceneRenderer
from seacam.sim.scene import SeaScene
from seacam.sim.scene_file import parse_scene

SCENE = """
name = "moving-visible"
frames = 2
seed = 3
[camera]
file = "CAMERA"
render = "visible"
exposure_ms = 8.0
rolling_shutter_ms = 20.0
[path]
altitude_m = 60.0
speed_mps = 12.0
camera_attitude_deg = [0.0, -40.0, 0.0]
attitude_noise_deg = [0.5, 0.5, 0.3]
[[path.vibration]]
axis = "pitch"
amplitude_px = 1.5
frequency_hz = 60.0
[sea]
wind_speed_mps = 5.0
"""


# a small frame (the Tau2's angles of view at a quarter of its pixels): the test stays fast
CAMERA = """
name = "small"
width_px = 160
height_px = 128
pixel_pitch_um = 17.0
focal_length_mm = 4.75
"""


def test_a_visible_frame_poses_its_camera_once_at_its_time_with_the_same_motion(monkeypatch, tmp_path):
    camera_file = tmp_path / "small.toml"
    camera_file.write_text(CAMERA)
    scene = parse_scene(SCENE.replace("CAMERA", camera_file.as_posix()))
    renderer = SceneRenderer(scene)
    time_s = scene.frame_time_s(1)
    posed = []
    original = SeaScene.camera_at

    def counted(self, t, index=None):
        posed.append(t)
        return original(self, t, index)

    monkeypatch.setattr(SeaScene, "camera_at", counted)
    frame = renderer.render(1)
    assert posed.count(time_s) == 1
    monkeypatch.setattr(SeaScene, "camera_at", original)
    # the same path and row shifts as posing the camera again (the pixel of a moving,
    # vibrating camera: a path of pixels, not zero)
    again = motion_path_px(scene, time_s, scene.sensor.exposure_s)
    assert np.abs(again).max() > 0.5
    np.testing.assert_array_equal(frame.motion_px, again)
    height = frame.camera.intrinsics.height
    np.testing.assert_array_equal(visible._rolling_shifts(scene, time_s, height, frame.camera),
                                  visible._rolling_shifts(scene, time_s, height, scene.camera_at(time_s)))


def test_the_tone_curve_is_the_clipped_square_root_bit_for_bit():
    """Gamma 1/2 of radiance clipped to [0, 1]: bit for bit numpy's clip then square root
    (the two passes it replaced, kept here as the reference), on values below 0, above 1,
    the ends themselves and tiny ones; and its square gives the clipped radiance back."""
    rng = np.random.default_rng(4)
    linear = (rng.random((40, 50, 3), dtype=np.float32) * 1.4 - 0.2)
    linear.reshape(-1)[:6] = [0.0, 1.0, -0.0, 1e-30, np.nextafter(np.float32(1), np.float32(0)), 2.5]
    reference = np.sqrt(np.clip(linear, 0.0, 1.0))
    toned = visible._tone(linear.copy())
    assert toned.dtype == np.float32
    np.testing.assert_array_equal(toned.view(np.uint32), reference.view(np.uint32))
    np.testing.assert_allclose(toned.astype(np.float64) ** 2, np.clip(linear, 0.0, 1.0), rtol=2.5e-7, atol=1e-37)
