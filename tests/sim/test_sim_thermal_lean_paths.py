"""The thermal frame's lean paths give the values of the full ones they replace, bit for
bit: the wave heights sampled alone (objects riding and hidden by the waves), the tiles'
variances (the coarse tile's once) and the cloud tile's threshold found once a tile (the
row sampler without heights: tests/sim/test_sim_waves.py)."""

from __future__ import annotations

import numpy as np

from seacam.sim.shading import wave_tiles
from seacam.sim.thermal import _cloud_tile, cloud_threshold
from seacam.sim.waves import WaveField, WaveSpectrum


def _field(time_s):
    field = WaveField(WaveSpectrum(7.0, fetch_m=30e3), np.random.default_rng(4), fine_cell_m=0.05)
    return field.at(time_s)


def test_heights_sampled_alone_are_the_full_samplings_heights():
    """At points with and without a pixel's wavelength (the fine tiles fading out), the
    heights alone equal :meth:`WaveField.sample`'s, bit for bit, and hold the finer
    tiles' share (a fine tile left out would change them)."""
    field = _field(3.0)
    rng = np.random.default_rng(8)
    north, east = rng.uniform(-300.0, 300.0, 500), rng.uniform(-300.0, 300.0, 500)
    for min_wavelength in (0.0, np.geomspace(0.01, 20.0, 500)):
        alone = field.sample_height(north, east, min_wavelength)
        assert alone.dtype == np.float32
        assert np.array_equal(alone, field.sample(north, east, min_wavelength)[0])
    coarse = WaveField.__new__(WaveField)
    coarse.__dict__.update(field.__dict__, cascades=field.cascades[:1], _tiles=field._tiles[:1])
    assert np.max(np.abs(field.sample_height(north, east) - coarse.sample_height(north, east))) > 1e-3


def test_the_tiles_variances_are_the_full_expressions():
    """Each tile's slope variance and each coarse level's, as the kernels receive them,
    equal np.var of the tile's slopes summed in float32 (the old path's expression), the
    coarse tile's shared with its level 0."""
    field = _field(7.3)
    _, _, _, mip_variances, _, variances = wave_tiles(field, 7.3)
    assert len(variances) == len(field._tiles) > 1
    for got, layers in zip(variances, field._tiles):
        assert got == float(np.var(layers[1]) + np.var(layers[2]))
    for got, layers in zip(mip_variances, field._levels[0]):
        assert got == float(np.var(layers[1]) + np.var(layers[2]))


def test_the_cloud_threshold_is_the_tiles_own_quantile_every_time():
    """The threshold equals numpy's quantile of the tile it is asked for, tile after tile
    and fraction after fraction (a cached value never answers for another tile), and the
    share of cells above it is the cloud fraction."""
    tiles = [_cloud_tile(seed) for seed in (1, 2, 1)]
    for fraction in (0.45, 0.8, 0.45):
        for tile in tiles:
            threshold = cloud_threshold(tile, fraction)
            assert threshold == float(np.quantile(tile, 1.0 - fraction))
            assert abs(np.mean(tile > threshold) - fraction) < 1e-4
    assert cloud_threshold(tiles[0], 0.45) != cloud_threshold(tiles[1], 0.45)
    wide = tiles[0].astype(np.float64)  # another dtype, the same values: its own quantile
    assert cloud_threshold(wide, 0.45) == float(np.quantile(wide, 0.55))
