"""The sensor's streamed noise (noise_draw='stream'): each value's normal a function of
(seed, position) alone, drawn a block at a time; checked against the normal's laws."""

from __future__ import annotations

import numpy as np
from scipy import stats

from seacam.sim.sensor import SensorModel

STREAM = SensorModel(noise_std=6.0, blur_sigma_px=0.0, bit_depth=16, noise_draw="stream")
STD = 6.0 * STREAM.full_scale / 255.0


def _normals(shape, seed):
    flat = np.full(shape, 0.5, np.float32)
    return (STREAM.apply(flat, np.random.default_rng(seed)).astype(np.float64) - 0.5 * STREAM.full_scale) / STD


def test_a_values_noise_depends_on_its_position_not_on_the_image_size():
    """The first 1000 x 37 values' noise is the same in an image of 1000 x 37 and in one of
    1000 x 1000 (blocks of 1024 cut at other places), and it differs from the next rows'."""
    small, large = _normals((37, 1000), 8), _normals((1000, 1000), 8)
    np.testing.assert_array_equal(small, large[:37])
    assert not np.array_equal(large[:37], large[37:74])


def test_neighbouring_draws_are_uncorrelated_and_the_wedges_and_tail_are_normal():
    """2 M draws: neighbours (across a block's edge too) and values a row apart have
    correlations within 5 standard errors of 0; the one-sided masses beyond 2.5, 3, 3.44
    (the tail's method) and 4 sigma, and in the wedge-heavy 1.5-2.5 band, are the
    normal's within 5 binomial standard errors."""
    z = _normals((2000, 1000), 21).ravel()
    n = z.size
    for lag in (1, 1023, 1024, 1000):
        assert abs(np.corrcoef(z[:-lag], z[lag:])[0, 1]) < 5.0 / np.sqrt(n)
    for lo, hi in ((1.5, 2.5), (2.5, np.inf), (3.0, np.inf), (3.44, np.inf), (4.0, np.inf)):
        expected = stats.norm.cdf(hi) - stats.norm.cdf(lo)
        for side in (z, -z):
            got = np.mean((side > lo) & (side <= hi))
            assert abs(got - expected) < 5.0 * np.sqrt(expected * (1 - expected) / n) + 2e-6
