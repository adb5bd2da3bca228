"""IAMSAR effort, area and POC map against the thesis's numbers (A.3, A.7.2-A.7.3)."""

import math

import numpy as np
import pytest
from pyproj import Transformer
from scipy.stats import norm

from seacam.errors import BadInputError
from seacam.geometry import load_camera
from seacam.search.area import (IAMSAR_SIGMA_FRACTION, iamsar_table_a1, load_poc_map,
                                poc_eq_a19, poc_normal, search_effort_m2, square_grid,
                                square_side_m, sweep_width_from_camera, total_effort_m2)

ATOL_M2 = 1e-3
ATOL_POC = 1e-12
# eq. A.19 is the thesis's fit, not the table: its 4 x 4 block sums differ from fig. A.1
# by up to 0.64 percentage points (centre 4.29% vs 4.93%)
ATOL_A19_VS_TABLE = 0.0065
# an integrated normal of sigma = 1.70 table cells reproduces the printed table
ATOL_NORMAL_VS_TABLE = 0.0001


def test_x8_search_effort_is_23_04_km2_and_48_by_48_cells():
    # A.7.2: V = 16 m/s, T = 60 min, W = 400 m
    effort = search_effort_m2(16.0, 3600.0, 400.0, fraction=1.0)
    assert effort == pytest.approx(23.04e6, abs=ATOL_M2)
    side = square_side_m(total_effort_m2([effort]))
    assert side == pytest.approx(4800.0, abs=1e-9)
    grid = square_grid(side, 100.0)
    assert grid.shape == (48, 48)
    assert grid.area_m2 == pytest.approx(23.04e6)


def test_effort_uses_85_percent_of_endurance_and_sums_over_facilities():
    one = search_effort_m2(16.0, 80 * 60.0, 400.0)
    assert one == pytest.approx(16.0 * 0.85 * 4800.0 * 400.0)
    assert total_effort_m2([one, one, one]) == pytest.approx(3 * one)


@pytest.mark.parametrize("grid", [poc_eq_a19(), poc_normal((48, 48), 100.0, 680.0),
                                  square_grid(3000.0, 100.0, "iamsar")])
def test_poc_sums_to_one_and_peaks_at_the_datum(grid):
    assert grid.rewards.sum() == pytest.approx(1.0, abs=ATOL_POC)
    peak = np.unravel_index(np.argmax(grid.rewards), grid.shape)
    centres = grid.cell_centres_ne()
    distance = np.hypot(*centres[peak])
    assert distance <= grid.cell_m / math.sqrt(2.0) + 1e-9  # a cell touching the datum
    assert np.all(grid.rewards >= 0)


def test_eq_a19_matches_its_printed_form_on_48_cells():
    m = np.arange(48)
    raw = 0.002946 * np.exp(-((m[:, None] - 23.5) ** 2 + (m[None, :] - 23.5) ** 2) / 108.28)
    np.testing.assert_allclose(poc_eq_a19().rewards, raw / raw.sum(), rtol=1e-12)
    assert raw.sum() == pytest.approx(1.0, abs=1e-4)  # the fit is close to a distribution


def test_eq_a19_agrees_with_the_iamsar_table_of_fig_a1():
    table = iamsar_table_a1()
    assert table.sum() == pytest.approx(0.998, abs=1e-9)  # rounding in the printed table
    blocks = poc_eq_a19().rewards.reshape(12, 4, 12, 4).sum(axis=(1, 3))
    assert np.abs(blocks - table).max() < ATOL_A19_VS_TABLE
    # both have the same central 2 x 2 peak and the same symmetry
    assert set(zip(*np.nonzero(np.isclose(blocks, blocks.max(), rtol=1e-12)))) == {(5, 5), (5, 6), (6, 5), (6, 6)}
    np.testing.assert_allclose(table, table[::-1, ::-1])


def test_integrated_normal_reproduces_the_iamsar_table():
    grid = poc_normal((12, 12), 400.0, IAMSAR_SIGMA_FRACTION * 4800.0)
    assert np.abs(grid.rewards - iamsar_table_a1()).max() < ATOL_NORMAL_VS_TABLE


def test_an_offset_datum_moves_the_normal_north_and_east():
    """POC north of the grid's centre line is Phi(d_n / sigma) and east of it Phi(d_e / sigma)
    (closed form; the grid spans +-7 sigma, so truncation is below 1e-11)."""
    sigma, d_n, d_e = 400.0, 300.0, -500.0
    grid = poc_normal((56, 56), 100.0, sigma, datum_ne=(d_n, d_e))
    north = grid.rewards[28:].sum()  # rows count northwards from the southern edge
    east = grid.rewards[:, 28:].sum()
    assert north == pytest.approx(norm.cdf(d_n / sigma), abs=1e-9)
    assert east == pytest.approx(norm.cdf(d_e / sigma), abs=1e-9)


def test_sweep_width_from_the_appendix_camera():
    # 640 px x 17 um / 7.5 mm at 400 m: 580.3 m across, 435.2 m along
    width, radius = sweep_width_from_camera(load_camera("ir-640x480-7.5mm"), 400.0)
    assert width == pytest.approx(400.0 * 640 * 17e-6 / 7.5e-3, rel=1e-9)
    assert radius == pytest.approx(0.5 * 400.0 * 480 * 17e-6 / 7.5e-3, rel=1e-9)


def test_user_poc_csv_is_read_north_up_and_normalised(tmp_path):
    path = tmp_path / "poc.csv"
    path.write_text("0,0,5\n0,1,0\n")  # first row is the northern edge
    grid, centre = load_poc_map(path, cell_m=50.0)
    assert centre is None
    assert grid.shape == (2, 3)
    assert grid.rewards[1, 2] == pytest.approx(5 / 6)  # north-east cell
    assert grid.rewards[0, 1] == pytest.approx(1 / 6)
    assert grid.origin_ne == (-50.0, -75.0)


def test_user_poc_geotiff(tmp_path):
    import rasterio
    from rasterio.transform import from_origin

    values = np.zeros((4, 6), dtype=np.float32)
    values[0, 5] = 3.0  # north-east corner
    values[3, 0] = 1.0
    path = tmp_path / "poc.tif"
    with rasterio.open(path, "w", driver="GTiff", width=6, height=4, count=1, dtype="float32",
                       crs="EPSG:32632", transform=from_origin(500000.0, 7060000.0, 100.0, 100.0)) as dst:
        dst.write(values, 1)
    grid, centre = load_poc_map(path)
    assert grid.cell_m == 100.0
    assert grid.rewards[3, 5] == pytest.approx(0.75)
    assert grid.rewards[0, 0] == pytest.approx(0.25)
    # the datum is the map's centre: 300 m east and 200 m south of the north-west corner
    # (UTM 32N), converted by pyproj here; half a cell (50 m) is 4.5e-4 deg of latitude
    # and 1.0e-3 deg of longitude
    to_wgs84 = Transformer.from_crs("EPSG:32632", "EPSG:4326", always_xy=True)
    lon, lat = to_wgs84.transform(500300.0, 7059800.0)
    assert centre[0] == pytest.approx(lat, abs=1e-7) and centre[1] == pytest.approx(lon, abs=1e-7)
    assert grid.origin_ne == (-200.0, -300.0)


@pytest.mark.parametrize("text", ["0,-1\n1,1\n", "0,nan\n1,1\n", "0,0\n0,0\n"])
def test_bad_poc_maps_are_rejected(tmp_path, text):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(BadInputError):
        load_poc_map(path, cell_m=100.0)


def test_bad_effort_inputs():
    with pytest.raises(BadInputError, match="speed_mps"):
        search_effort_m2(0.0, 3600.0, 400.0)
    with pytest.raises(BadInputError, match="sweep_width_m"):
        search_effort_m2(16.0, 3600.0, -1.0)
