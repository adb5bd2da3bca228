"""The drawn DSM surface: cubic-spline reconstruction of cell means / point heights."""

from __future__ import annotations

import math

import affine
import numpy as np
import pytest
import rasterio
from scipy import ndimage
from scipy.special import erf

from seacam.errors import BadInputError
from seacam.terrain import Dsm, downsample, generate_dsm, read_dsm, write_dsm
from seacam.terrain.dsm import MAX_REFINED_CELLS, refine_dsm
from seacam.terrain.skyline_elements import SkylineConfig, skyline_elements

CELL = 20.0
ORIGIN = affine.Affine(CELL, 0.0, 500_000.0, 0.0, -CELL, 7_650_000.0)


def _gaussian_hill(n: int, sigma_m: float, height_m: float, base_m: float):
    """(cell means, cell-edge coordinates) of base + height * exp(-r^2 / 2 sigma^2) over an
    n x n grid centred on the summit: the means exactly, by the error function."""
    edges = (np.arange(n + 1) - n / 2) * CELL
    cdf = 0.5 * (1.0 + erf(edges / (sigma_m * math.sqrt(2.0))))
    mean_1d = np.diff(cdf) * sigma_m * math.sqrt(2.0 * math.pi) / CELL
    return base_m + height_m * np.outer(mean_1d, mean_1d), edges


def _fine_truth(edges, factor, sigma_m, height_m, base_m):
    centres = edges[0] + (np.arange((len(edges) - 1) * factor) + 0.5) * CELL / factor
    return base_m + height_m * np.exp(-(centres[:, None] ** 2 + centres[None, :] ** 2) / (2 * sigma_m ** 2))


@pytest.mark.parametrize("factor", [2, 4])
def test_area_means_rebuild_a_summit_that_bilinear_loses(factor):
    # A 300 m hill two cells wide: its cell means sit 19 m below the summit; the spline
    # with those cell means comes within 0.2 m of the true surface everywhere.
    means, edges = _gaussian_hill(60, 40.0, 300.0, 100.0)
    truth = _fine_truth(edges, factor, 40.0, 300.0, 100.0)
    dsm = Dsm(means.astype(np.float32), ORIGIN, "EPSG:25833", surface="area")
    fine = refine_dsm(dsm, factor)
    assert fine.shape == (60 * factor, 60 * factor) and fine.surface == "bilinear"
    assert fine.bounds == pytest.approx(dsm.bounds)
    assert np.abs(fine.heights_m - truth).max() < 0.2
    as_drawn = refine_dsm(dsm.with_surface("bilinear"), factor)
    assert as_drawn is dsm.with_surface("bilinear") or as_drawn.shape == dsm.shape
    assert truth.max() - means.max() > 15.0


def test_point_heights_are_interpolated():
    centres = (np.arange(60) - 29.5) * CELL
    heights = 100.0 + 300.0 * np.exp(-(centres[:, None] ** 2 + centres[None, :] ** 2) / (2 * 40.0 ** 2))
    dsm = Dsm(heights.astype(np.float32), ORIGIN, "EPSG:25833", surface="point")
    fine = refine_dsm(dsm, 3)
    # odd factor: the middle fine cell of each coarse cell has the same centre
    np.testing.assert_allclose(fine.heights_m[1::3, 1::3], dsm.heights_m, atol=1e-3)
    edges = (np.arange(61) - 30) * CELL
    assert np.abs(fine.heights_m - _fine_truth(edges, 3, 40.0, 300.0, 100.0)).max() < 0.5


def test_area_reconstruction_keeps_the_cell_means():
    rng = np.random.default_rng(4)
    heights = ndimage.gaussian_filter(rng.normal(size=(50, 70)), 2.0) * 2000.0 + 3000.0
    dsm = Dsm(heights.astype(np.float32), ORIGIN, "EPSG:25833", surface="area")
    back = downsample(refine_dsm(dsm, 16), 16).heights_m
    # the mean of 16 x 16 fine centres is the cell integral to the midpoint rule's
    # (h_xx + h_yy) cell^2 / (24 * 16^2), twice for safety; the edges follow mirror boundaries
    midpoint_rule = 2.0 * np.abs(ndimage.laplace(heights)).max() / (24 * 16 ** 2)
    inner = (slice(3, -3), slice(3, -3))
    assert np.abs(back - dsm.heights_m)[inner].max() < midpoint_rule


def test_sea_stays_flat_and_nothing_sinks_below_it():
    heights = np.zeros((40, 40), np.float32)
    heights[:, 20:] = 400.0  # a 400 m cliff rising from the sea
    dsm = Dsm(heights, ORIGIN, "EPSG:25833", surface="area")
    fine = refine_dsm(dsm, 2).heights_m
    assert fine.min() >= 0.0
    assert np.all(fine[:, :38] == 0.0)  # the sea more than one cell off the cliff: exactly 0
    assert np.all(fine[:, 42:] >= 399.0 - 1e-3)


def test_nodata_stays_nodata():
    rng = np.random.default_rng(1)
    heights = (ndimage.gaussian_filter(rng.normal(size=(30, 30)), 2.0) * 500 + 600).astype(np.float32)
    heights[10:13, 5:9] = np.nan
    fine = refine_dsm(Dsm(heights, ORIGIN, "EPSG:25833", surface="point"), 2).heights_m
    assert np.isnan(fine[20:26, 10:18]).all()
    assert np.isfinite(fine[:16]).all() and np.isfinite(fine[30:]).all()
    with pytest.raises(BadInputError, match="no data"):
        refine_dsm(Dsm(np.full((4, 4), np.nan, np.float32), ORIGIN, "EPSG:25833"), 2)


def test_refusals():
    dsm = Dsm(np.ones((10, 10), np.float32), ORIGIN, "EPSG:25833")
    with pytest.raises(BadInputError, match="factor"):
        refine_dsm(dsm, 0)
    with pytest.raises(BadInputError, match="surface"):
        Dsm(np.ones((10, 10), np.float32), ORIGIN, "EPSG:25833", surface="cubic")
    side = int(math.isqrt(MAX_REFINED_CELLS // 4)) + 1
    big = Dsm(np.zeros((side, side), np.float32), ORIGIN, "EPSG:25833")
    with pytest.raises(BadInputError, match="crop"):
        refine_dsm(big, 2)
    as_drawn = refine_dsm(dsm, 2, surface="bilinear")
    assert as_drawn.surface == "bilinear" and as_drawn.shape == dsm.shape
    assert refine_dsm(dsm.with_surface("point"), 1).surface == "bilinear"


def test_a_dsm_too_large_to_refine_is_drawn_at_its_cell_centres(monkeypatch):
    import seacam.terrain.dsm as dsm_module

    means, _ = _gaussian_hill(60, 40.0, 300.0, 100.0)
    dsm = Dsm(means.astype(np.float32), ORIGIN, "EPSG:25833", surface="area")
    monkeypatch.setattr(dsm_module, "MAX_REFINED_CELLS", 60 * 60 * 3)
    drawn = dsm.drawn()
    assert drawn.shape == dsm.shape and drawn.surface == "bilinear"
    # the spline's heights at the centres: the summit's four cells rise above their means
    assert drawn.heights_m.max() > means.max() + 5.0


def test_surface_kinds_of_sources(tmp_path, real_data):
    assert read_dsm(real_data("dem", "N69E018.hgt")).surface == "point"
    assert read_dsm(real_data("dem", "longyearbyen_utm33n_20m.tif")).surface == "area"
    generated = generate_dsm(64, 10.0, seed=2)
    assert generated.surface == "bilinear"  # the simulator draws its scenes as they are
    assert downsample(generated, 2).surface == "area"
    for surface in ("area", "point", "bilinear"):
        path = write_dsm(generated.with_surface(surface), tmp_path / f"{surface}.tif")
        assert read_dsm(path).surface == surface
    # a GeoTIFF of point heights written by another tool
    with rasterio.open(tmp_path / "bilinear.tif") as src:
        profile, data = src.profile, src.read(1)
    with rasterio.open(tmp_path / "other.tif", "w", **profile) as dst:
        dst.write(data, 1)
        dst.update_tags(AREA_OR_POINT="Point")
    assert read_dsm(tmp_path / "other.tif").surface == "point"
    # AREA_OR_POINT edited after seacam wrote it wins over seacam's own tag
    with rasterio.open(tmp_path / "bilinear.tif", "r+") as dst:
        dst.update_tags(AREA_OR_POINT="Area")
    assert read_dsm(tmp_path / "bilinear.tif").surface == "area"
    assert read_dsm(tmp_path / "bilinear.tif", surface="point").surface == "point"
    assert downsample(generated.with_surface("area"), 2, "decimate").surface == "point"
    assert downsample(generated, 2, "max").surface == "bilinear"


def _sea_camera(dsm, where):
    from seacam.geometry import crs_to_geodetic

    rows, cols = dsm.shape
    box = (slice(rows // 3, 2 * rows // 3), slice(cols // 3, 2 * cols // 3))
    sea = np.argwhere(dsm.heights_m[box] == 0.0)
    assert len(sea), where
    row, col = sea[len(sea) // 2] + (rows // 3, cols // 3)
    x, y = dsm.xy_of(row, col)
    return tuple(float(v) for v in crs_to_geodetic(x, y, dsm.crs))


def test_drawn_surface_is_cached_and_used_by_skyline_elements():
    dsm = downsample(generate_dsm(600, 10.0, seed=5, max_height_m=900.0), 2)
    assert dsm.drawn() is dsm.drawn()
    assert dsm.drawn().shape == (600, 600)
    bilinear = dsm.with_surface("bilinear")
    assert bilinear.drawn() is bilinear
    # a skyline over the reconstructed summits stands higher than over the bilinear ones
    lat, lon = _sea_camera(dsm, "no sea near the middle")
    config = SkylineConfig(n_lines=360)
    drawn = skyline_elements(dsm, lat, lon, 100.0, config)
    flat = skyline_elements(bilinear, lat, lon, 100.0, config)
    land = ~drawn.is_sea_horizon & ~flat.is_sea_horizon
    assert land.sum() > 100
    assert np.mean(drawn.elevation_rad[land] - flat.elevation_rad[land]) > 0.0


def test_coarse_dsm_skyline_is_closer_to_the_fine_one():
    # The attitude benchmark's situation in small: a 20 m block-mean DSM of a 10 m one.
    # Over the bilinear surface of the means the skyline sinks; over the reconstructed
    # one its mean error shrinks at least threefold.
    fine = generate_dsm(1500, 10.0, seed=3, max_height_m=1200.0)
    coarse = downsample(fine, 2)
    lat, lon = _sea_camera(fine, "no sea near the middle")
    config = SkylineConfig(n_lines=720)
    truth = skyline_elements(fine, lat, lon, 100.0, config)
    land = ~truth.is_sea_horizon
    errors = {}
    for name, dsm in (("drawn", coarse), ("bilinear", coarse.with_surface("bilinear"))):
        e = skyline_elements(dsm, lat, lon, 100.0, config)
        keep = land & ~e.is_sea_horizon
        errors[name] = float(np.mean(e.elevation_rad[keep] - truth.elevation_rad[keep]))
    assert errors["bilinear"] < 0.0
    assert abs(errors["drawn"]) < abs(errors["bilinear"]) / 3.0


@pytest.mark.parametrize("surface", ["area", "point"])
def test_scattered_sampler_draws_the_same_surface_as_the_refined_grid(surface):
    from seacam.terrain.dsm_surface import SplineSampler

    coast = downsample(generate_dsm(160, 10.0, seed=4, max_height_m=800.0), 2).with_surface(surface)
    heights = coast.heights_m.copy()
    heights[5:8, 30:33] = np.nan
    dsm = Dsm(heights, coast.transform, coast.crs, surface=surface)
    fine = refine_dsm(dsm, 2).heights_m
    rows, cols = np.meshgrid((np.arange(fine.shape[0]) + 0.5) / 2 - 0.5, (np.arange(fine.shape[1]) + 0.5) / 2 - 0.5,
                             indexing="ij")
    inner = (rows >= 0) & (cols >= 0) & (rows <= dsm.shape[0] - 1) & (cols <= dsm.shape[1] - 1)
    sampled = SplineSampler(dsm.heights_m, surface)(rows[inner], cols[inner])
    np.testing.assert_allclose(sampled, fine[inner], atol=1e-3)
    assert np.isnan(sampled).sum() > 0 and np.isnan(SplineSampler(dsm.heights_m, surface)(-1.0, 3.0))


def test_roughness_is_the_local_relief_at_the_grid_scale():
    i, j = np.mgrid[0:40, 0:50].astype(np.float64)
    inner_r, inner_c = (v.ravel() for v in np.mgrid[2:38, 2:48])
    plane = Dsm((100.0 + 3.0 * i - 2.0 * j).astype(np.float32), ORIGIN, "EPSG:25833")
    assert np.abs(plane.roughness_at_m(inner_r, inner_c)).max() < 1e-3  # a slope has no relief
    bowl_heights = (1000.0 + 0.5 * (i - 20) ** 2 + 0.5 * (j - 25) ** 2).astype(np.float32)
    bowl = Dsm(bowl_heights, ORIGIN, "EPSG:25833")
    # the discrete Laplacian of a (i^2 + j^2) is 4 a everywhere
    np.testing.assert_allclose(bowl.roughness_at_m(inner_r, inner_c), 2.0, atol=1e-2)
    # nodata in the window is filled, an all-nodata window is 0, indices are clipped
    holed = bowl_heights.copy()
    holed[10, 10] = np.nan
    holed[30:36, 30:36] = np.nan
    dsm = Dsm(holed, ORIGIN, "EPSG:25833")
    values = dsm.roughness_at_m([10, 32, 0, 39], [10, 32, -3, 60])
    assert np.all(np.isfinite(values)) and values[1] == 0.0 and values[0] > 0.0


def test_skyline_elements_carry_the_given_dsm_roughness_at_each_element():
    from seacam.geometry import geodetic_to_crs

    dsm = downsample(generate_dsm(600, 10.0, seed=5, max_height_m=900.0), 2)
    lat, lon = _sea_camera(dsm, "no sea near the middle")
    e = skyline_elements(dsm, lat, lon, 100.0, SkylineConfig(n_lines=360))
    land = ~e.is_sea_horizon
    assert e.dsm_cell_m == dsm.cell_size_m and land.sum() > 100
    x, y = geodetic_to_crs(e.element_lat_deg[land], e.element_lon_deg[land], dsm.crs)
    row, col = dsm.rowcol_of(np.asarray(x), np.asarray(y))
    np.testing.assert_allclose(e.dsm_roughness_m[land], dsm.roughness_at_m(np.rint(row), np.rint(col)),
                               rtol=1e-6)
    assert np.all(e.dsm_roughness_m[~land] == 0.0) and e.dsm_roughness_m[land].max() > 1.0
