"""Terms a frame no longer computes, or computes once a scene: the visible frame's wave
tiles without the long waves' slopes (its kernel does not read them) hold the same values
as with them, bit for bit; the thermal renderer's cloud threshold is found once, not each
frame, and gives the frame that finding it each frame gives."""

from __future__ import annotations

import numpy as np

from seacam.sim import thermal
from seacam.sim.render import SceneRenderer
from seacam.sim.scene_file import parse_scene
from seacam.sim.shading import wave_tiles
from seacam.sim.waves import WaveField, WaveSpectrum
from test_sim_visible_stages import CAMERA  # its small frame (160 x 128): the tests stay fast

SCENE = """
name = "small-RENDER"
frames = 3
seed = 3
[camera]
file = "CAMERA"
render = "RENDER"
exposure_ms = 8.0
[path]
altitude_m = 60.0
speed_mps = 12.0
camera_attitude_deg = [0.0, -40.0, 0.0]
[sea]
wind_speed_mps = 6.0
[sky]
cloud_fraction = 0.45
cloud_cell_m = 150.0
"""


def _scene(tmp_path, render):
    camera_file = tmp_path / "small.toml"
    camera_file.write_text(CAMERA)
    return parse_scene(SCENE.replace("CAMERA", camera_file.as_posix()).replace("RENDER", render))


def _field():
    return WaveField(WaveSpectrum(7.0, fetch_m=30e3), np.random.default_rng(4), fine_cell_m=0.5)


def test_wave_tiles_without_the_long_slopes_hold_the_same_values():
    """Without the long slopes: the slopes, pyramid and variances equal the full tiles'
    bit for bit at every footprint level, the coarse levels hold 3 fields (the two long
    slopes' inverse FFTs not done) and the long-slope array is empty; asking for them
    afterwards at the same time computes them, equal to a fresh field's."""
    time_s, footprint = 4.2, 40.0
    lean = _field()
    without = wave_tiles(lean, time_s, footprint, long_slopes=False)
    assert all(len(layers) == 3 for layers in lean._levels[0]) and len(lean._levels[0]) > 2
    full = wave_tiles(_field(), time_s, footprint)
    assert without[2].size == 0 and full[2].size > 0 and np.abs(full[2]).max() > 1e-3
    for got, want in zip(without[:2] + without[3:], full[:2] + full[3:]):
        np.testing.assert_array_equal(got, want)
    again = wave_tiles(lean, time_s, footprint)  # the same instant, now with them
    assert all(len(layers) == 5 for layers in lean._levels[0])
    for got, want in zip(again, full):
        np.testing.assert_array_equal(got, want)


def test_a_visible_frame_computes_no_long_slopes(tmp_path):
    renderer = SceneRenderer(_scene(tmp_path, "visible"))
    renderer.render(1, motion=False)
    assert len(renderer.waves._levels[0][0]) == 3
    thermal_renderer = SceneRenderer(_scene(tmp_path, "thermal"))  # the thermal kernel reads them
    thermal_renderer.render(1, motion=False)
    assert len(thermal_renderer.waves._levels[0][0]) == 5


def test_the_thermal_renderer_finds_its_cloud_threshold_once(monkeypatch, tmp_path):
    """The renderer finds the threshold when it is made and not in its frames, and its
    frames equal those rendered with the threshold found for each frame."""
    calls = []
    original = thermal.cloud_threshold

    def counted(tile, fraction):
        calls.append(fraction)
        return original(tile, fraction)

    monkeypatch.setattr(thermal, "cloud_threshold", counted)
    scene = _scene(tmp_path, "thermal")
    renderer = SceneRenderer(scene)
    assert calls == [0.45]
    frames = [renderer.render(index) for index in (0, 2)]
    assert calls == [0.45]
    for index, frame in zip((0, 2), frames):
        rng = np.random.default_rng([renderer.seed, 2, index])
        alone = thermal.render_thermal(scene, index, renderer.waves, rng, True, renderer._pattern, renderer._clouds)
        np.testing.assert_array_equal(frame.image, alone.image)
    assert len(calls) == 3  # found again in each frame rendered without it


def test_the_footprint_levels_filters_are_found_once_and_stay_right():
    """The levels' box filters are found once a tile (held, the same arrays frame after
    frame), and the levels at a second instant equal a fresh field's at that instant, bit
    for bit (a held filter does not carry anything of the first instant)."""
    time_a, time_b, count = 1.3, 7.9, 4
    held = _field()
    coarse = held.cascades[0]
    coarse.levels(time_a, count)
    filters = dict(coarse._level_filters)
    assert sorted(filters) == [1, 2, 3]
    second = coarse.levels(time_b, count)
    assert all(coarse._level_filters[level] is filters[level] for level in filters)
    fresh = _field().cascades[0].levels(time_b, count)
    for got, want in zip(second, fresh):
        assert len(got) == len(want) == 5
        for a, b in zip(got, want):
            np.testing.assert_array_equal(a, b)
