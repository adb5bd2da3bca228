"""The sensor's fused pass (noise_draw='stream': motion kernel, rolling-shutter row shifts,
Gaussian, noise and quantisation a few rows at a time) against the same stages run one
after the other over the whole image (:meth:`SensorModel.optics`, cv2's filters) and the
same streamed noise: the same values but for float32 rounding, which moves a value across
a rounding step now and then (at most one count, in a small share of the values)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from seacam.sim.sensor import _ZIG_F, _ZIG_K, _ZIG_W, SensorModel, _quantise_streamed

# float32 sums in another order differ by ~1e-7 of full scale: a 16-bit count (1.5e-5 of it)
# flips in ~0.3 % of the values (measured up to 0.25 %), an 8-bit grey level in ~3e-5
MAX_COUNTS = 1
SHARE_16_BIT, SHARE_8_BIT = 0.01, 1e-3
# a motion path of several pixels diagonal, and row shifts reaching past the edges (mirrored)
MOTION_PX = np.array([[-2.3, 1.1], [0.0, 0.0], [1.7, -0.6], [3.1, -1.9]])


def _scene(shape, seed=0):
    """A textured test image in [0, 1] with edges and clipped areas."""
    image = cv2.GaussianBlur(np.random.default_rng(seed).random(shape).astype(np.float32), (0, 0), 2.0)
    return np.clip((image - image.mean()) * 8.0 + 0.5, 0.0, 1.0).astype(np.float32)


def _shifts(height):
    return np.column_stack([np.linspace(-3.2, 4.5, height), np.linspace(-2.7, 2.1, height)])


def _staged(sensor, image, rng, motion, shifts):
    """The reference: the stages over the whole image, then the streamed noise."""
    signal = np.ascontiguousarray(sensor.optics(image, motion, shifts)).reshape(-1)
    out = np.empty(image.shape, sensor.dtype)
    seed = int(rng.integers(0, 2**63))
    _quantise_streamed(signal, seed, float(sensor.full_scale), sensor.noise_std * sensor.full_scale / 255.0,
                       sensor.full_scale ** 2 / sensor.full_well_e if sensor.full_well_e > 0 else 0.0,
                       _ZIG_K, _ZIG_W, _ZIG_F, out.reshape(-1), 0, sensor.noise_std > 0 or sensor.full_well_e > 0)
    return out


@pytest.mark.parametrize("shape", [(37, 53, 3), (64, 80)])
@pytest.mark.parametrize("blur", [0.0, 0.7, 1.6])
@pytest.mark.parametrize("motion, shifted", [(False, False), (True, False), (False, True), (True, True)])
def test_fused_pass_is_the_stages_one_after_the_other(shape, blur, motion, shifted):
    image = _scene(shape)
    path = MOTION_PX if motion else None
    shifts = _shifts(shape[0]) if shifted else None
    for bits, noise, well, share in ((16, 0.0, 0.0, SHARE_16_BIT), (8, 1.5, 6000.0, SHARE_8_BIT)):
        sensor = SensorModel(noise_std=noise, blur_sigma_px=blur, bit_depth=bits, full_well_e=well,
                             noise_draw="stream")
        fused = sensor.apply(image, np.random.default_rng(5), path, shifts).astype(np.int64)
        staged = _staged(sensor, image, np.random.default_rng(5), path, shifts).astype(np.int64)
        difference = np.abs(fused - staged)
        assert difference.max() <= MAX_COUNTS
        assert np.mean(difference > 0) <= share


def test_each_stage_moves_the_image_far_more_than_the_tolerance():
    """So that the comparison above would see a stage the fused pass left out: leaving out
    the motion, the row shifts or the blur changes 16-bit values by thousands of counts."""
    image = _scene((64, 80, 3))
    sensor = SensorModel(noise_std=0.0, blur_sigma_px=1.6, bit_depth=16, noise_draw="stream")
    full = sensor.apply(image, None, MOTION_PX, _shifts(64)).astype(np.int64)
    for path, shifts, blur in ((None, _shifts(64), 1.6), (MOTION_PX, None, 1.6), (MOTION_PX, _shifts(64), 0.0)):
        other = SensorModel(noise_std=0.0, blur_sigma_px=blur, bit_depth=16, noise_draw="stream")
        assert np.abs(other.apply(image, None, path, shifts).astype(np.int64) - full).max() > 1000
