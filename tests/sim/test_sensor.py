"""The sensor model: noise, blur and quantisation as specified, seeded, reusable."""

from __future__ import annotations

import numpy as np
import pytest

from seacam.errors import BadInputError
from seacam.sim import SensorModel

NOISE_RTOL = 0.03   # sample std of 250k pixels
EDGE_ATOL_PX = 0.05


def test_noise_has_the_asked_std_in_8_bit_grey_levels():
    flat = np.full((500, 500), 0.5, np.float32)
    image = SensorModel(noise_std=4.0, blur_sigma_px=0.0).apply(flat, np.random.default_rng(1))
    assert image.dtype == np.uint8
    assert image.std() == pytest.approx(4.0, rel=NOISE_RTOL)
    assert image.mean() == pytest.approx(0.5 * 255, abs=0.1)


def test_higher_bit_depths_scale_signal_and_noise():
    flat = np.full((400, 400), 0.25, np.float32)
    image = SensorModel(noise_std=2.0, blur_sigma_px=0.0, bit_depth=12).apply(flat, np.random.default_rng(2))
    assert image.dtype == np.uint16
    assert image.mean() == pytest.approx(0.25 * 4095, abs=0.5)
    assert image.std() == pytest.approx(2.0 * 4095 / 255, rel=NOISE_RTOL)
    assert SensorModel(noise_std=0, blur_sigma_px=0, bit_depth=12).apply(np.ones((2, 2)), None).max() == 4095


def test_blur_keeps_an_edge_in_place_and_spreads_it():
    rows = np.arange(64, dtype=np.float64)[:, None]
    edge_row = 30.3
    step = np.clip(rows - edge_row + 0.5, 0.0, 1.0) * np.ones((1, 8))  # box-filtered step
    sensor = SensorModel(noise_std=0.0, blur_sigma_px=1.5, bit_depth=16)
    image = sensor.apply(step, np.random.default_rng(0)).astype(float) / sensor.full_scale
    column = image[:, 4]
    k = int(np.flatnonzero(column >= 0.5)[0])
    crossing = k - 1 + (0.5 - column[k - 1]) / (column[k] - column[k - 1])
    assert crossing == pytest.approx(edge_row, abs=EDGE_ATOL_PX)
    # the 10-90 % rise of a Gaussian edge is 2.56 sigma
    rise = np.interp(0.9, column, rows[:, 0]) - np.interp(0.1, column, rows[:, 0])
    assert rise == pytest.approx(2.56 * 1.5, rel=0.08)


def test_seeded_and_clipped():
    image = np.linspace(-0.2, 1.2, 1000, dtype=np.float32).reshape(10, 100)
    sensor = SensorModel(noise_std=3.0, blur_sigma_px=0.5)
    a = sensor.apply(image, np.random.default_rng(7))
    np.testing.assert_array_equal(a, sensor.apply(image, np.random.default_rng(7)))
    assert not np.array_equal(a, sensor.apply(image, np.random.default_rng(8)))
    assert a.min() == 0 and a.max() == 255


@pytest.mark.parametrize("kwargs, field", [({"noise_std": -1}, "noise_std"), ({"bit_depth": 7}, "bit_depth"),
                                           ({"blur_sigma_px": float("nan")}, "blur_sigma_px"),
                                           ({"noise_draw": "fast"}, "noise_draw")])
def test_bad_settings_are_bad_input(kwargs, field):
    with pytest.raises(BadInputError, match=field):
        SensorModel(**kwargs)


def test_bad_image_shape():
    with pytest.raises(BadInputError, match="image_float"):
        SensorModel().apply(np.zeros(10), np.random.default_rng(0))


def test_streamed_noise_is_gaussian_with_the_asked_std_and_seeded():
    """noise_draw='stream' (the sea renderers'): the same distribution as numpy's draw —
    mean 0, the asked std, the normal's mass in each band out to the ziggurat's tail
    (|z| > 3.44) — and the same bytes for the same Generator, others for another."""
    from scipy import stats

    sensor = SensorModel(noise_std=6.0, blur_sigma_px=0.0, bit_depth=16, noise_draw="stream")
    flat = np.full((1000, 1000), 0.5, np.float32)
    out = sensor.apply(flat, np.random.default_rng(3))
    std = 6.0 * sensor.full_scale / 255.0
    z = (out.astype(np.float64) - 0.5 * sensor.full_scale) / std
    assert abs(z.mean()) < 0.005 and abs(z.std() - 1.0) < 0.005
    edges = np.array([0.0, 0.5, 1.0, 2.0, 3.0, 3.44, np.inf])
    expected = 2.0 * np.diff(stats.norm.cdf(edges))
    got = np.histogram(np.abs(z), edges)[0] / z.size
    # 5 binomial standard errors of 1e6 draws (rounding to counts is 0.006 sigma wide)
    assert np.all(np.abs(got - expected) < 5.0 * np.sqrt(expected * (1 - expected) / z.size) + 1e-4)
    np.testing.assert_array_equal(out, sensor.apply(flat, np.random.default_rng(3)))
    assert not np.array_equal(out, sensor.apply(flat, np.random.default_rng(4)))
