"""The thermal sea's radiometry against independent truths: a Monte Carlo of Cox-Munk
facets for the rough-sea look-up, the smooth-water Fresnel limit, and a far sea that is
as smooth as its mean with a horizon the shared detector finds to within a pixel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seacam.geometry.earth import effective_radius_m
from seacam.sim.render import SceneRenderer
from seacam.sim.scene_file import load_scene
from seacam.sim.shading import fresnel_water
from seacam.sim.thermal import ROUGH_ELEVATIONS, ROUGH_MAX_VARIANCE, ROUGH_VARIANCES, band_radiance, rough_sea_lut

SEA_L = float(band_radiance(288.15))
SKY = load_scene("shore-horizon").lwir_sky(0.0, effective_radius_m(6.371e6))  # the clear sky seen from the sea


def _lut_index(variance, elevation_deg):
    i = variance / ROUGH_MAX_VARIANCE * (ROUGH_VARIANCES - 1)
    j = elevation_deg / 90.0 * (ROUGH_ELEVATIONS - 1)
    assert i == int(i) and j == int(j)
    return int(i), int(j)


def test_a_flat_sea_has_the_emissivity_of_smooth_water():
    lut = rough_sea_lut(SEA_L, SKY)
    for elevation in (2.0, 10.0, 30.0, 60.0, 90.0):
        i, j = _lut_index(0.0, elevation)
        incidence_cos = math.sin(math.radians(elevation))
        assert lut[0, i, j] == pytest.approx(1.0 - float(fresnel_water(incidence_cos, 1.22, 0.05)), abs=2e-3)


@pytest.mark.parametrize("variance,elevation", [(0.03, 5.0), (0.03, 20.0), (0.06, 10.0), (0.06, 45.0)])
def test_rough_sea_emissivity_is_the_facet_average_of_a_monte_carlo(variance, elevation):
    rng = np.random.default_rng(7)
    slopes = rng.normal(0.0, math.sqrt(variance / 2.0), (400_000, 2))
    e = math.radians(elevation)
    view = np.array([math.cos(e), 0.0, math.sin(e)])  # looking down at elevation e (N, E, D)
    normal = np.column_stack([-slopes, -np.ones(len(slopes))])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    cos_i = -(normal @ view)
    seen = np.clip(cos_i, 0.0, None) / -normal[:, 2]  # projected area of each facet on the view
    emissivity = 1.0 - fresnel_water(np.clip(cos_i, 0.0, 1.0), 1.22, 0.05)
    expected = float((emissivity * seen).sum() / seen.sum())
    i, j = _lut_index(variance, elevation)
    assert rough_sea_lut(SEA_L, SKY)[0, i, j] == pytest.approx(expected, abs=3e-3)


def test_roughness_raises_the_emissivity_towards_grazing_views():
    lut = rough_sea_lut(SEA_L, SKY)
    smooth, rough = _lut_index(0.0, 5.0), _lut_index(0.06, 5.0)
    assert lut[0][rough] > lut[0][smooth] + 0.2  # Masuda et al. 1988: ~0.45 smooth -> ~0.7 at 5 deg


def test_far_sea_is_smooth_and_the_shared_detector_finds_the_horizon():
    """Just below the horizon a pixel covers hundreds of metres of waves: only the sensor's
    noise is left from pixel to pixel; and the horizon detector finds the horizon in most
    frames to within a pixel (the far sea shows its long waves, as a real one: the
    detector misses it in some frames, as it misses 10 % of the real ones by 2 px)."""
    from seacam.attitude.skyline.detect import detect_skyline

    scene = load_scene("shore-horizon")
    renderer = SceneRenderer(scene)
    errors = []
    for index in range(6):
        frame = renderer.render(index)
        raw = frame.image.astype(np.float64)
        row = int(np.nanmax(frame.horizon_v))
        # within 10 rows below the horizon: the sensor's noise (NETD 50 mK at 60 counts/K =
        # 3 counts; pixel-to-pixel differences: the fixed pattern across the frame is smooth)
        band = raw[row + 3:row + 10]
        assert np.std(np.diff(band, axis=1)) / math.sqrt(2.0) < 1.5 * 0.05 * 60.0
        lo, hi = np.percentile(raw, [0.5, 99.5])
        image = np.clip((raw - lo) / (hi - lo) * 255, 0, 255).astype(np.uint8)
        found = detect_skyline(image)
        columns = np.flatnonzero(np.isfinite(frame.horizon_v))
        rows = np.interp(columns, found.columns, found.rows)
        errors.append(float(np.median(np.abs(rows - frame.horizon_v[columns]))))
    assert np.median(errors) < 1.0
    assert np.mean(np.asarray(errors) < 1.0) >= 2 / 3


def test_a_far_pixel_still_sees_the_long_waves_it_resolves():
    """20-40 rows below the horizon (300-600 m from a camera 12 m up) a pixel's footprint
    along the line of sight is 5-20 m: it averages the short waves but resolves the
    long ones (peak 30 m at 6 m/s), whose slopes tilt the view and modulate the sea's
    radiance from row to row well above the sensor's noise (NETD 50 mK = 3 counts).
    Without the footprint levels the sea there is the noise alone."""
    scene = load_scene("shore-horizon")
    frame = SceneRenderer(scene).render(0)
    raw = frame.image.astype(np.float64)
    row = int(np.nanmax(frame.horizon_v))
    band = raw[row + 20:row + 40]
    noise = scene.netd_k * scene.counts_per_k
    assert np.std(np.diff(band, axis=1)) / math.sqrt(2.0) < 1.2 * noise  # across: smooth
    assert np.std(np.diff(band, axis=0)) / math.sqrt(2.0) > 2.0 * noise  # along: the long waves


@pytest.mark.parametrize("name, index", [("thermal-flight", 21), ("shore-horizon", 0)])
def test_a_frame_computes_only_the_footprint_levels_it_reads(name, index):
    """The coarse tile's far footprint levels are computed only as far as the frame's
    largest pixel footprint reads them: near nadir none of them, at the horizon all. The
    frame is byte for byte the one rendered with every level at hand."""
    scene = load_scene(name)
    lean = SceneRenderer(scene)
    frame = lean.render(index)
    computed = len(lean.waves._levels[0])
    full = SceneRenderer(scene)
    full.waves.at(scene.frame_time_s(index))  # every level, cached for the frame's time
    assert len(full.waves._levels[0]) == full.waves.level_counts[0]
    if name == "thermal-flight":
        assert computed == 1
    else:
        assert computed == lean.waves.level_counts[0]
    assert np.array_equal(full.render(index).image, frame.image)
