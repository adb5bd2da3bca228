"""Raster files that would be read wrong or not at all: units other than metres, absurd
headers, non-finite or rotated transforms, no data; for DSMs and for search's POC maps."""

from __future__ import annotations

import os
import warnings

import affine
import numpy as np
import pyproj
import pytest
import rasterio

from seacam.errors import BadInputError
from seacam.search.area import load_poc_map
from seacam.terrain import Dsm, generate_dsm, read_dsm, write_dsm
from seacam.terrain.raster_io import MAX_RASTER_CELLS, read_raster
from seacam.terrain.resample import reproject_dsm

US_FOOT_M = 1200.0 / 3937.0  # the US survey foot, exactly
LONG_ISLAND_FT = "EPSG:2263"  # NAD83 / New York Long Island (ftUS)
ORIGIN_FT = (984_000.0, 210_000.0)  # west, north edges, ftUS: Manhattan


def _geotiff(path, values, transform, crs="EPSG:32633", nodata=None, units=None, tags=None):
    values = np.asarray(values, dtype=np.float32)
    with rasterio.open(path, "w", driver="GTiff", width=values.shape[1], height=values.shape[0], count=1,
                       dtype="float32", crs=crs, transform=transform, nodata=nodata) as dst:
        dst.write(values, 1)
        if units is not None:
            dst.units = (units,)
        if tags:
            dst.update_tags(**tags)
    return path


def _plane_ft(rows=40, cols=50):
    """Heights (ftUS) of a tilted plane: 100 ft + 0.5 ft per column eastwards + 0.2 per row southwards."""
    row, col = np.mgrid[0:rows, 0:cols].astype(np.float64)
    return 100.0 + 0.5 * col + 0.2 * row


@pytest.mark.parametrize("crs, units", [(LONG_ISLAND_FT, "us-ft"), (f"{LONG_ISLAND_FT}+6360", None)])
def test_a_dsm_in_us_survey_feet_is_read_in_metres(tmp_path, crs, units):
    # heights and cells in US survey feet: stated by the band's unit type, or by a compound CRS
    # whose vertical part (NAVD88 height, ftUS) is in feet
    transform = affine.Affine(30.0, 0.0, ORIGIN_FT[0], 0.0, -30.0, ORIGIN_FT[1])
    path = _geotiff(tmp_path / "ft.tif", _plane_ft(), transform, crs=crs, units=units,
                    tags={"AREA_OR_POINT": "Point", "SEACAM_SURFACE": "bilinear"})  # drawn as a plane
    dsm = read_dsm(path)
    assert dsm.crs.to_epsg() == 32618  # UTM 18N, metres
    assert dsm.crs.axis_info[0].unit_name == "metre"
    # cells: 30 ft on the ground (UTM's scale factor there is 0.9996-1.0004)
    assert dsm.cell_size_m == pytest.approx(30.0 * US_FOOT_M, rel=5e-4)
    # a point of the plane, mapped by pyproj from feet to UTM, has the plane's height in metres
    col, row = 21.3, 17.8
    x_ft, y_ft = ORIGIN_FT[0] + 30.0 * col, ORIGIN_FT[1] - 30.0 * row
    x, y = pyproj.Transformer.from_crs(LONG_ISLAND_FT, "EPSG:32618", always_xy=True).transform(x_ft, y_ft)
    expected_ft = 100.0 + 0.5 * (col - 0.5) + 0.2 * (row - 0.5)  # the plane through the cell centres
    assert float(dsm.sample_bilinear(x, y)) == pytest.approx(expected_ft * US_FOOT_M, abs=1e-3)


def test_international_feet_and_metres_as_band_units(tmp_path):
    transform = affine.Affine(10.0, 0.0, 500_000.0, 0.0, -10.0, 7_700_000.0)
    heights = np.full((20, 20), 1000.0)
    assert np.nanmax(read_dsm(_geotiff(tmp_path / "ft.tif", heights, transform, units="ft")).heights_m) \
        == pytest.approx(304.8, abs=1e-3)
    assert np.nanmax(read_dsm(_geotiff(tmp_path / "m.tif", heights, transform, units="metre")).heights_m) == 1000.0
    with pytest.raises(BadInputError, match="unknown unit 'furlong'"):
        read_dsm(_geotiff(tmp_path / "furlong.tif", heights, transform, units="furlong"))


def test_a_dsm_in_feet_that_does_not_say_its_heights_unit_is_refused(tmp_path):
    transform = affine.Affine(30.0, 0.0, ORIGIN_FT[0], 0.0, -30.0, ORIGIN_FT[1])
    path = _geotiff(tmp_path / "ft.tif", _plane_ft(), transform, crs=LONG_ISLAND_FT)
    with pytest.raises(BadInputError, match=r"ft\.tif: dsm: its CRS is in US survey foot .* unit its heights"):
        read_dsm(path)


def test_a_dsm_record_in_feet_is_refused():
    transform = affine.Affine(30.0, 0.0, ORIGIN_FT[0], 0.0, -30.0, ORIGIN_FT[1])
    with pytest.raises(BadInputError, match="crs: must be in metres, got US survey foot"):
        Dsm(np.zeros((4, 4), np.float32), transform, LONG_ISLAND_FT)


def test_a_poc_map_in_us_survey_feet_has_metre_cells(tmp_path):
    cell_ft = 100.0 / US_FOOT_M  # 100 m cells
    values = np.zeros((4, 6))
    values[0, 5], values[3, 0] = 3.0, 1.0
    transform = affine.Affine(cell_ft, 0.0, ORIGIN_FT[0], 0.0, -cell_ft, ORIGIN_FT[1])
    grid, centre = load_poc_map(_geotiff(tmp_path / "poc.tif", values, transform, crs=LONG_ISLAND_FT))
    assert grid.cell_m == pytest.approx(100.0, rel=1e-12)
    assert grid.origin_ne == pytest.approx((-200.0, -300.0), rel=1e-12)
    assert grid.rewards[3, 5] == pytest.approx(0.75) and grid.rewards[0, 0] == pytest.approx(0.25)
    x_ft, y_ft = ORIGIN_FT[0] + 3 * cell_ft, ORIGIN_FT[1] - 2 * cell_ft
    lon, lat = pyproj.Transformer.from_crs(LONG_ISLAND_FT, "EPSG:4326", always_xy=True).transform(x_ft, y_ft)
    assert centre == pytest.approx((lat, lon), abs=1e-9)


def _sparse_geotiff(path, side):
    """A GeoTIFF whose header claims side x side cells, its tiles never written (a small file)."""
    with rasterio.open(path, "w", driver="GTiff", width=side, height=side, count=1, dtype="float32",
                       crs="EPSG:32633", transform=affine.Affine(1.0, 0, 500_000.0, 0, -1.0, 7_700_000.0),
                       tiled=True, blockxsize=512, blockysize=512, sparse_ok=True, nodata=0.0):
        pass
    return path


def test_rasters_claiming_absurd_sizes_are_refused_before_reading(tmp_path):
    side = 100_000
    assert side * side > MAX_RASTER_CELLS
    path = _sparse_geotiff(tmp_path / "huge.tif", side)
    assert path.stat().st_size < 1e8  # nothing like the 40 GB it claims
    with pytest.raises(BadInputError, match=r"huge\.tif: dsm: its header claims 100,000 x 100,000 cells"):
        read_dsm(path)
    with pytest.raises(BadInputError, match=r"poc_map: its header claims"):
        load_poc_map(path)


def test_a_reprojection_that_would_explode_is_refused():
    # 10 x 10 cells of 10 deg x 0.00001 deg: square 1 m output cells over 100 deg of longitude
    transform = affine.Affine(10.0, 0.0, 0.0, 0.0, -1e-5, 60.0)
    with pytest.raises(BadInputError, match="would be .* cells"):
        reproject_dsm(np.ones((10, 10), np.float32), transform, "EPSG:4326", "EPSG:32631")


@pytest.mark.parametrize("transform, problem", [
    (affine.Affine(float("nan"), 0.0, 500_000.0, 0.0, -10.0, 7_700_000.0), "not finite"),
    (affine.Affine(10.0, 0.0, float("inf"), 0.0, -10.0, 7_700_000.0), "not finite"),
    (affine.Affine(10.0, 2.0, 500_000.0, 0.0, -10.0, 7_700_000.0), "north-up"),
    (affine.Affine(1e300, 0.0, 500_000.0, 0.0, -1e300, 7_700_000.0), "beyond any place on Earth"),
])
def test_bad_transforms_are_refused(tmp_path, transform, problem):
    path = _geotiff(tmp_path / "bad.tif", np.ones((5, 5)), transform)
    with pytest.raises(BadInputError, match=f"bad.tif: dsm: .*{problem}"):
        read_dsm(path)
    with pytest.raises(BadInputError, match=f"poc_map: .*{problem}"):
        load_poc_map(path)


def test_a_dsm_record_with_zero_sized_cells_is_refused():
    with pytest.raises(BadInputError, match="transform: must be finite with cells of non-zero size"):
        Dsm(np.zeros((4, 4), np.float32), affine.Affine(0.0, 0, 500_000.0, 0, -10.0, 7_700_000.0), "EPSG:32633")


def test_rasters_with_nodata_everywhere_are_refused(tmp_path):
    transform = affine.Affine(10.0, 0.0, 500_000.0, 0.0, -10.0, 7_700_000.0)
    path = _geotiff(tmp_path / "empty.tif", np.full((8, 8), -9999.0), transform, nodata=-9999.0)
    with pytest.raises(BadInputError, match=r"empty\.tif: dsm: has no data: every cell is nodata"):
        read_dsm(path)
    with pytest.raises(BadInputError, match=r"poc_map: has no data"):
        load_poc_map(path)
    with pytest.raises(BadInputError, match="has no data"):
        read_dsm(_geotiff(tmp_path / "nan.tif", np.full((8, 8), np.nan), transform))
    voids = tmp_path / "N10E010.hgt"
    np.full((5, 5), -32768, dtype=">i2").tofile(voids)
    with pytest.raises(BadInputError, match="every sample is a void"):
        read_dsm(voids)


def test_undeclared_nodata_and_infinite_heights(tmp_path):
    transform = affine.Affine(10.0, 0.0, 500_000.0, 0.0, -10.0, 7_700_000.0)
    heights = np.full((8, 8), 120.0)
    heights[2, 3] = -3.4028235e38  # a nodata value the file does not declare
    with pytest.raises(BadInputError, match="heights of 3.40282e\\+38 m, beyond any surface on Earth"):
        read_dsm(_geotiff(tmp_path / "undeclared.tif", heights, transform))
    heights[2, 3] = np.inf
    dsm = read_dsm(_geotiff(tmp_path / "inf.tif", heights, transform))
    assert np.isnan(dsm.heights_m[2, 3]) and np.isfinite(np.delete(dsm.heights_m.ravel(), 2 * 8 + 3)).all()


def test_a_truncated_geotiff_is_bad_input(tmp_path):
    transform = affine.Affine(10.0, 0.0, 500_000.0, 0.0, -10.0, 7_700_000.0)
    path = _geotiff(tmp_path / "whole.tif", np.random.default_rng(0).random((300, 300)) * 500, transform)
    cut = tmp_path / "cut.tif"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(BadInputError, match=r"dsm: cannot read .*cut\.tif"):
        read_dsm(cut)
    with pytest.raises(BadInputError, match="poc_map: cannot read"):
        read_raster(cut, "poc_map")


def test_write_dsm_is_atomic_with_the_usual_permissions(tmp_path):
    dsm = generate_dsm(64, 10.0, seed=1)
    path = write_dsm(dsm, tmp_path / "out.tif")
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask  # not the owner-only mode of a temporary file
    assert [p.name for p in tmp_path.iterdir()] == ["out.tif"]
    with rasterio.open(path) as src:
        assert src.units == ("metre",)
    np.testing.assert_array_equal(read_dsm(path).heights_m, dsm.heights_m)
    with pytest.raises(BadInputError, match="exists"):
        write_dsm(dsm, path)


def test_a_raster_without_georeference_is_refused_without_a_warning(tmp_path):
    path = tmp_path / "plain.tif"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # rasterio warns on writing it too
        with rasterio.open(path, "w", driver="GTiff", width=30, height=30, count=1, dtype="float32") as dst:
            dst.write(np.ones((30, 30), np.float32), 1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning would print before the CLI's one line
        with pytest.raises(BadInputError, match=r"plain\.tif: dsm: has no geotransform"):
            read_dsm(path)
        with pytest.raises(BadInputError, match=r"poc_map: has no geotransform"):
            load_poc_map(path)


def test_bad_rasters_on_the_command_line_exit_2_with_one_line(tmp_path, capsys):
    from seacam.cli import main

    not_a_tiff = tmp_path / "text.tif"
    not_a_tiff.write_text("not a GeoTIFF\n")
    for path, problem in ((_sparse_geotiff(tmp_path / "huge.tif", 100_000), "its header claims"),
                          (not_a_tiff, "not recognized as being in a supported file format")):
        code = main(["attitude", "skyline-elements", "--dsm", str(path), "--position", "69.4,15.0,100",
                     "--out", str(tmp_path / "elements.csv")])
        err = capsys.readouterr().err
        assert code == 2 and problem in err and err.count("\n") == 1, err
        assert not (tmp_path / "elements.csv").exists()
