"""DSM input: GeoTIFFs (CRS, transform, nodata), SRTM tiles reprojected to UTM, the generator."""

from __future__ import annotations

import math

import affine
import numpy as np
import pyproj
import pytest
import rasterio
from scipy import ndimage

from seacam.terrain import Dsm, downsample, generate_dsm, read_dsm, write_dsm
from seacam.cli import main
from seacam.errors import BadInputError
from seacam.geometry import crs_to_geodetic

ATOL_M = 1e-3         # reprojection against an independent interpolation
CELL_RTOL = 1e-3      # reprojected cell size against the closed form


def test_geotiff_crs_transform_and_nodata(real_data):
    path = real_data("dem", "longyearbyen_utm33n_20m.tif")
    dsm = read_dsm(path)
    assert dsm.crs.to_epsg() == 25833
    assert dsm.shape == (54, 50)
    assert tuple(dsm.transform)[:6] == (20.0, 0.0, 505570.0, 0.0, -20.0, 8673630.0)
    assert dsm.cell_size_m == 20.0
    with rasterio.open(path) as src:
        raw = src.read(1)
        nodata = src.nodata
    missing = (raw == nodata) | np.isnan(raw)
    assert missing.sum() == 103
    np.testing.assert_array_equal(np.isnan(dsm.heights_m), missing)
    valid = dsm.heights_m[~missing]
    assert 342.0 <= valid.min() and valid.max() <= 781.0
    # a cell centre samples its own value; bounds are the outer edges
    row, col = np.argwhere(~missing)[7]
    x, y = dsm.xy_of(row, col)
    assert dsm.sample_bilinear(x, y) == pytest.approx(raw[row, col], abs=1e-4)
    assert dsm.bounds == (505570.0, 8673630.0 - 54 * 20.0, 505570.0 + 50 * 20.0, 8673630.0)


@pytest.mark.parametrize("tile, zone", [("N69E018", 32634), ("N63E009", 32632)])
def test_hgt_reprojected_to_local_utm(real_data, tile, zone):
    path = real_data("dem", f"{tile}.hgt")
    dsm = read_dsm(path)
    assert dsm.crs.to_epsg() == zone
    raw = np.fromfile(path, dtype=">i2").reshape(401, 401).astype(float)
    lat0, lon0 = int(tile[1:3]), int(tile[4:7])
    # cells: the finer native spacing (east-west) measured at the tile's centre
    lat_c = math.radians(lat0 + 0.5)
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    east_west_m = a * math.cos(lat_c) / math.sqrt(1 - e2 * math.sin(lat_c) ** 2) * math.radians(1 / 400)
    assert dsm.cell_size_m == pytest.approx(east_west_m, rel=CELL_RTOL)
    heights = dsm.heights_m[np.isfinite(dsm.heights_m)]
    # the posts' cubic spline may rise a little above the highest post, at a summit
    assert heights.min() == 0.0 and 900.0 < heights.max() < raw.max() + 50.0
    assert dsm.surface == "point"
    assert (heights == 0.0).mean() > 0.1  # the sea stays exactly 0
    # against scipy's own cubic B-spline interpolation of the raw posts in (lat, lon), where
    # the limiter leaves it alone (between four land posts, within their range)
    rng = np.random.default_rng(3)
    rows = rng.integers(0, dsm.shape[0], 400)
    cols = rng.integers(0, dsm.shape[1], 400)
    x, y = dsm.xy_of(rows, cols)
    lat, lon = (np.asarray(v) for v in crs_to_geodetic(x, y, dsm.crs))
    post_row, post_col = (lat0 + 1 - lat) * 400.0, (lon - lon0) * 400.0
    inside = (post_row >= 0) & (post_row <= 400) & (post_col >= 0) & (post_col <= 400)
    post_row, post_col = post_row[inside], post_col[inside]
    expected = ndimage.map_coordinates(raw, [post_row, post_col], order=3, mode="mirror")
    r0 = np.minimum(np.floor(post_row).astype(int), 399)
    c0 = np.minimum(np.floor(post_col).astype(int), 399)
    around = np.stack([raw[r0, c0], raw[r0 + 1, c0], raw[r0, c0 + 1], raw[r0 + 1, c0 + 1]])
    free = (around.min(axis=0) > 0) & (expected >= around.min(axis=0)) & (expected <= around.max(axis=0))
    got = dsm.heights_m[rows[inside], cols[inside]]
    assert free.sum() > 150
    np.testing.assert_allclose(got[free], expected[free], rtol=1e-6, atol=ATOL_M)


def test_hgt_to_a_chosen_crs(real_data):
    dsm = read_dsm(real_data("dem", "N69E018.hgt"), target_crs="EPSG:32633")
    assert dsm.crs.to_epsg() == 32633


def _georeferenced(tmp_path, crs, name="plain.tif"):
    path = tmp_path / name
    heights = np.arange(30 * 40, dtype=np.float32).reshape(30, 40)
    kwargs = {} if crs is None else {"crs": crs}
    transform = affine.Affine(10, 0, 500000, 0, -10, 7700000) if crs != "EPSG:4326" else \
        affine.Affine(0.001, 0, 15.0, 0, -0.001, 69.0)
    with rasterio.open(path, "w", driver="GTiff", width=40, height=30, count=1, dtype="float32",
                       transform=transform, **kwargs) as dst:
        dst.write(heights, 1)
    return path


def test_dsm_without_crs_is_bad_input(tmp_path):
    path = _georeferenced(tmp_path, None)
    with pytest.raises(BadInputError, match=r"plain.tif: crs: missing"):
        read_dsm(path)
    code = main(["attitude", "skyline-elements", "--dsm", str(path), "--position", "69,15,10",
                 "--out", str(tmp_path / "e.csv")])
    assert code == 2
    assert not (tmp_path / "e.csv").exists()


def test_geographic_geotiff_is_reprojected(tmp_path):
    dsm = read_dsm(_georeferenced(tmp_path, "EPSG:4326"))
    assert dsm.crs.is_projected and dsm.crs.to_epsg() == 32633
    # 0.001 deg of longitude at 69 N is the finer spacing
    assert dsm.cell_size_m == pytest.approx(40.0, rel=0.02)


def test_camera_outside_the_dsm(real_data, tmp_path):
    dsm = read_dsm(real_data("dem", "N69E018.hgt"))
    with pytest.raises(BadInputError, match=r"position: \(60\.000000, 18\.500000\) lies outside"):
        dsm.position_xy(60.0, 18.5)
    code = main(["attitude", "skyline-elements", "--dsm", str(real_data("dem", "N69E018.hgt")),
                 "--position", "60,18.5,10", "--out", str(tmp_path / "e.csv")])
    assert code == 2


def test_missing_file_is_bad_input(tmp_path):
    with pytest.raises(BadInputError, match="no such file"):
        read_dsm(tmp_path / "nope.tif")


def test_generated_dsm_round_trips_as_geotiff(tmp_path):
    dsm = generate_dsm(300, 10.0, seed=4)
    assert dsm.crs.to_epsg() == 25833 and dsm.cell_size_m == 10.0
    heights = dsm.heights_m
    assert (heights == 0.0).mean() > 0.2 and (heights > 0).mean() > 0.2
    assert heights.max() == pytest.approx(1000.0)
    assert heights.min() == 0.0  # no negative heights: the sea is exactly 0
    path = write_dsm(dsm, tmp_path / "gen.tif")
    back = read_dsm(path)
    assert back.crs.to_epsg() == 25833
    assert tuple(back.transform) == tuple(dsm.transform)
    np.testing.assert_array_equal(back.heights_m, heights)
    with pytest.raises(BadInputError, match="exists"):
        write_dsm(dsm, path)


def test_generator_is_seeded_and_placed():
    a = generate_dsm(128, 10.0, seed=1)
    b = generate_dsm(128, 10.0, seed=1)
    c = generate_dsm(128, 10.0, seed=2)
    np.testing.assert_array_equal(a.heights_m, b.heights_m)
    assert not np.array_equal(a.heights_m, c.heights_m)
    left, bottom, right, top = a.bounds
    lat, lon = crs_to_geodetic((left + right) / 2, (bottom + top) / 2, a.crs)
    assert float(lat) == pytest.approx(69.0, abs=0.01) and float(lon) == pytest.approx(16.0, abs=0.01)
    assert not generate_dsm(64, 10.0, open_sea=True).heights_m.any()
    ring = generate_dsm(400, 10.0, seed=3, sea_radius_m=1500.0)
    yy, xx = np.mgrid[0:400, 0:400]
    assert not ring.heights_m[np.hypot(yy - 200, xx - 200) * 10.0 < 1400.0].any()


def test_downsample_is_a_block_mean():
    heights = np.arange(36, dtype=np.float32).reshape(6, 6)
    heights[0, 0] = np.nan
    dsm = Dsm(heights, affine.Affine(10, 0, 500000, 0, -10, 7700000), pyproj.CRS.from_epsg(25833))
    half = downsample(dsm, 2)
    assert half.shape == (3, 3) and half.cell_size_m == 20.0
    assert half.heights_m[0, 0] == pytest.approx((1 + 6 + 7) / 3)
    assert half.heights_m[2, 2] == pytest.approx((28 + 29 + 34 + 35) / 4)
    assert half.xy_of(0, 0) == (500010.0, 7699990.0)


def test_geographic_dsm_object_is_refused():
    with pytest.raises(BadInputError, match="projected"):
        Dsm(np.zeros((4, 4), np.float32), affine.Affine(0.1, 0, 15, 0, -0.1, 69), pyproj.CRS.from_epsg(4326))


def test_downsample_decimate_and_max():
    dsm = generate_dsm(64, 10.0, seed=5)
    every = downsample(dsm, 2, "decimate")
    assert every.cell_size_m == 20.0 and every.shape == (32, 32)
    # the coarse grid passes through the kept original heights, at the same places
    x, y = dsm.xy_of(10, 20)
    assert float(every.sample_bilinear(x, y)) == pytest.approx(float(dsm.heights_m[10, 20]), abs=1e-3)
    top = downsample(dsm, 2, "max")
    assert top.heights_m[3, 4] == dsm.heights_m[6:8, 8:10].max()
    with pytest.raises(BadInputError, match="method"):
        downsample(dsm, 2, "median")
