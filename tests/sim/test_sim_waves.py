"""The wave tiles and the sampler the kernels read them with, against independent truths:
the complex inverse FFT of Tessendorf's full spectrum, a plain periodic bilinear reading
of each footprint level by the documented rule, and the camera's own rays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seacam.sim.render import SceneRenderer
from seacam.sim.scene_file import load_scene
from seacam.sim.shading import pixel_ray, row_rays, wave_sample_row, wave_tiles
from seacam.sim.waves import WaveField, WaveSpectrum


def _field(seed=4):
    return WaveField(WaveSpectrum(7.0, fetch_m=30e3), np.random.default_rng(seed), fine_cell_m=0.05)


def _full_spectrum(cascade, time_s):
    """Tessendorf's h(k, t) = h0(k) e^{i w t} + conj(h0(-k)) e^{-i w t} on the whole grid."""
    phase = np.exp(1j * cascade.omega * time_s)
    return cascade.h0 * phase + cascade.h0_minus_conj * np.conj(phase)


@pytest.mark.parametrize("time_s", [0.0, 7.3, 901.25])
def test_real_fft_tiles_equal_the_complex_fft_of_the_full_spectrum(time_s):
    """The tiles come from half spectra (irfft2 of the Hermitian field's half, evolved in
    one numba pass): they equal the real part of numpy's complex inverse FFT of the full
    spectrum (sum of the modes: times n^2), heights and slopes, to 1e-6 of their range;
    and the footprint level L is the same for the spectrum low-passed by the box's
    Gaussian and cut to the level's grid."""
    field = _field()
    for cascade in field.cascades:
        spectrum = _full_spectrum(cascade, time_s)
        n = cascade.n
        levels = cascade.levels(time_s, 3 if cascade is field.cascades[0] else 1)
        for layer, factor in ((0, 1.0), (1, 1j * cascade.kn), (2, 1j * cascade.ke)):
            want = (np.fft.ifft2(spectrum * factor) * n * n).real
            got = levels[0][layer]
            assert np.max(np.abs(got - want)) < 1e-6 * np.ptp(want)
        if cascade is field.cascades[0]:
            long_x = (np.fft.ifft2(spectrum * 1j * cascade.kn * cascade.long_pass) * n * n).real
            assert np.max(np.abs(levels[0][3] - long_x)) < 1e-6 * np.ptp(long_x)
            # level 2 with the spectrum cleared from the level's Nyquist up (where the half
            # and the full spectrum's grids hold their Nyquist modes on opposite sides)
            level = 2
            m = n >> level
            index = np.abs(np.fft.fftfreq(n, 1.0 / n))
            beyond = (index[:, None] >= m // 2) | (index[None, :] >= m // 2)
            cascade.h0[beyond], cascade.h0_minus_conj[beyond] = 0.0, 0.0
            del cascade._half
            low_levels = cascade.levels(time_s, level + 1)
            sigma2 = (2.0**level * cascade.cell_m) ** 2 / 12.0
            low = _full_spectrum(cascade, time_s) * np.exp(-0.5 * sigma2 * (cascade.kn**2 + cascade.ke**2))
            keep = np.r_[0:m // 2, n - m // 2:n]  # the level's grid holds the wavenumbers below its Nyquist
            want = (np.fft.ifft2(low[np.ix_(keep, keep)]) * m * m).real
            assert np.max(np.abs(low_levels[level][0] - want)) < 1e-6 * np.ptp(want)


def _bilinear(grid, x_cells, y_cells):
    """A periodic (m, m) grid at column x, row y (in cells), bilinear, numpy."""
    m = grid.shape[0]
    x0, y0 = np.floor(x_cells), np.floor(y_cells)
    fx, fy = x_cells - x0, y_cells - y0
    j0, i0 = x0.astype(int) % m, y0.astype(int) % m
    j1, i1 = (j0 + 1) % m, (i0 + 1) % m
    return ((1 - fy) * ((1 - fx) * grid[i0, j0] + fx * grid[i0, j1])
            + fy * ((1 - fx) * grid[i1, j0] + fx * grid[i1, j1]))


def _reference(field, north, east, footprint):
    """The documented rule, point by point in numpy: the coarse tile at the footprint
    level whose cells match the footprint (2^l cells), linearly between two levels,
    fading out past the last; each finer tile with weight min(2 - footprint / cell, 1)."""
    coarse = field.cascades[0]
    levels = field._levels[0]
    top = len(levels) - 1
    out = np.zeros((5, north.size))
    for p, (n_m, e_m, fp) in enumerate(zip(north, east, footprint)):
        ratio, level = fp / coarse.cell_m, 0
        while ratio > 2.0 and level < top:
            ratio, level = ratio / 2.0, level + 1
        share, weight = 0.0, 1.0
        if ratio > 1.0:
            share, weight = (ratio - 1.0, 1.0) if level < top else (0.0, max(2.0 - ratio, 0.0))

        def at(lv, layer):
            cell = coarse.cell_m * 2**lv
            return float(_bilinear(levels[lv][layer], np.array(e_m / cell), np.array(n_m / cell)))

        values = np.array([at(level, k) for k in (0, 1, 2)])
        variance = np.var(levels[level][1]) + np.var(levels[level][2])
        if share > 0.0:
            values += share * (np.array([at(level + 1, k) for k in (0, 1, 2)]) - values)
            variance += share * (np.var(levels[level + 1][1]) + np.var(levels[level + 1][2]) - variance)
        out[:, p] = weight * np.array([values[0], values[1], values[2], variance, 0.0])[:5]
        for c in field.cascades[1:]:
            w = min(2.0 - fp / c.cell_m, 1.0)
            if w <= 0.0:
                continue
            cs, sn = math.cos(c.rotation_rad), math.sin(c.rotation_rad)
            x, y = cs * n_m + sn * e_m, -sn * n_m + cs * e_m  # the tile's axes
            tiles = field._tiles[field.cascades.index(c)]
            gx = float(_bilinear(tiles[1], np.array(y / c.cell_m), np.array(x / c.cell_m)))
            gy = float(_bilinear(tiles[2], np.array(y / c.cell_m), np.array(x / c.cell_m)))
            out[1, p] += w * (cs * gx - sn * gy)
            out[2, p] += w * (sn * gx + cs * gy)
            out[3, p] += w * (np.var(tiles[1]) + np.var(tiles[2]))
    return out


def test_row_sampler_is_the_documented_rule_at_every_footprint():
    """One row of points from 0.01 to 300 m of footprint (every case: near the camera
    with both finer tiles, a finer tile fading, the coarse tile's levels and the blend
    between two, its fade past the last level) equals the rule read point by point from
    the FFT fields (numpy bilinear, the levels as WaveField made them), to float32's
    precision; the finer tiles' share, which a dropped tile would lose, is far above it.
    Asked for no heights (the thermal kernel's call), the rest is the same bit for bit."""
    field = _field().at(12.5)
    tiles = wave_tiles(field, 12.5)
    rng = np.random.default_rng(3)
    width = 400
    footprint = np.geomspace(0.01, 300.0, width)
    north, east = rng.uniform(-800.0, 800.0, width), rng.uniform(-800.0, 800.0, width)
    got = [np.full(width, np.nan) for _ in range(6)]
    wave_sample_row(*tiles, north, east, footprint, *got)
    lean = [np.full(width, np.nan) for _ in range(5)]
    wave_sample_row(*tiles, north, east, footprint, np.empty(0), *lean)
    assert all(np.array_equal(a, b) for a, b in zip(lean, got[1:]))
    want = _reference(field, north, east, footprint)
    slope_scale = math.sqrt(tiles[3][0])
    for k, name in enumerate(("height", "slope_n", "slope_e", "resolved")):
        scale = float(np.ptp(field.grid(0))) if k == 0 else (tiles[3][0] if k == 3 else slope_scale)
        assert np.max(np.abs(got[k] - want[k])) < 1e-5 * scale, name
    fine_share = np.abs(want[1] - _reference(_coarse_only(field), north, east, footprint)[1])
    assert np.max(fine_share) > 100 * 1e-5 * slope_scale
    assert np.all(got[3][1:] <= got[3][:-1] + 1e-12)  # the resolved variance falls as the footprint grows
    assert got[0][-1] == 0.0 and got[3][-1] == 0.0  # past the last level the coarse tile has faded out


def _coarse_only(field):
    """The field without its finer tiles (for the size of their share)."""
    lean = object.__new__(WaveField)
    lean.__dict__.update(field.__dict__)
    lean.cascades = field.cascades[:1]
    lean._tiles = field._tiles[:1]
    return lean


def test_row_sampler_long_waves_and_skipped_pixels():
    """The long waves' slopes come out where asked (the coarse tile's long-pass layer at
    the pixel's level, from the FFT fields) and not where sn0/se0 are empty; a pixel of
    negative footprint is left untouched."""
    field = _field().at(3.0)
    tiles = wave_tiles(field, 3.0)
    north, east = np.array([10.3, -52.7, 400.0]), np.array([7.9, 13.1, -90.0])
    footprint = np.array([0.2, -1.0, 0.2])
    got = [np.full(3, np.nan) for _ in range(6)]
    wave_sample_row(*tiles, north, east, footprint, *got)
    cell = field.cascades[0].cell_m
    long_n = _bilinear(field._levels[0][0][3], east / cell, north / cell)  # the tile is not turned
    assert np.allclose(got[4][[0, 2]], long_n[[0, 2]], atol=1e-6 * np.ptp(field._levels[0][0][3]))
    assert all(np.isnan(g[1]) for g in got)
    lean = [np.full(3, np.nan) for _ in range(4)]
    wave_sample_row(*tiles, north, east, footprint, *lean, np.empty(0), np.empty(0))
    assert np.array_equal(lean[1], got[1], equal_nan=True)


def test_row_rays_are_the_per_pixel_rays_and_the_cameras():
    """The rays of a row, blended once per row, are the per-pixel bilinear rays (another
    order of the same sums) and, at the coarse grid's nodes, the camera's own rays."""
    scene = load_scene("visible-flight")
    camera = scene.camera_at(scene.frame_time_s(1500), 1500)
    from seacam.sim.frame import frame_geometry

    geometry = frame_geometry(camera)
    width = camera.intrinsics.width
    dn, de, dd = np.empty(width), np.empty(width), np.empty(width)
    for v in (0, 5, 600, 1080, camera.intrinsics.height - 1):
        row_rays(geometry.rays_coarse, float(geometry.step), v, dn, de, dd)
        each = np.array([pixel_ray(geometry.rays_coarse, float(geometry.step), u, v) for u in range(0, width, 37)])
        assert np.max(np.abs(np.column_stack([dn, de, dd])[::37] - each)) < 1e-12
    row_rays(geometry.rays_coarse, float(geometry.step), 8 * 40, dn, de, dd)
    nodes = np.arange(0, width, 8 * 25, dtype=float)
    truth = camera.pixel_rays_ned(np.column_stack([nodes, np.full(nodes.size, 8.0 * 40)]))
    assert np.max(np.abs(np.column_stack([dn, de, dd])[nodes.astype(int)] - truth)) < 1e-9


def test_the_visible_row_kernel_shades_every_pixel(monkeypatch):
    """The visible kernel goes a row at a time in pieces (CHUNK pixels): every pixel of a
    4K frame with sky, horizon and sea is written (an image filled with NaN comes back
    finite), the sky above the horizon and the sea below."""
    from seacam.sim import visible

    scene = load_scene("visible-flight")
    renderer = SceneRenderer(scene)
    seen = {}
    kernel = visible._shade
    monkeypatch.setattr(visible, "_shade", lambda *args: seen.setdefault("args", args))
    renderer.render(1500, motion=False)
    image = np.full_like(seen["args"][0], np.nan)
    kernel(image, *seen["args"][1:])
    assert np.isfinite(image).all()
    horizon = int(np.nanmax(seen["args"][4]))
    assert image[:horizon - 5, :, 2].mean() > image[horizon + 5:, :, 2].mean()  # sky brighter than sea


NADIR_VISIBLE = """
name = "nadir-visible"
frames = 1
seed = 5
[camera]
name = "flir-tau2-19mm"
render = "visible"
exposure_ms = 0.0
[path]
altitude_m = 60.0
camera_attitude_deg = [0.0, -90.0, 0.0]
[sea]
wind_speed_mps = 6.0
[sun]
elevation_deg = 40.0
azimuth_deg = 30.0
"""


def test_a_visible_frame_near_nadir_computes_no_far_level_and_renders_the_same():
    """The visible renderer, like the thermal one, computes the coarse tile's footprint
    levels only as far as its pixels read them: looking straight down from 60 m, none
    beyond the tile itself, and the frame is byte for byte the one with every level."""
    from seacam.sim.scene_file import parse_scene

    scene = parse_scene(NADIR_VISIBLE)
    lean = SceneRenderer(scene)
    frame = lean.render(0)
    assert len(lean.waves._levels[0]) == 1
    full = SceneRenderer(scene)
    full.waves.at(scene.frame_time_s(0))  # every level, cached for the frame's time
    assert len(full.waves._levels[0]) == full.waves.level_counts[0] > 1
    assert np.array_equal(full.render(0).image, frame.image)
