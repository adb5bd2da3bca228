"""Skyline elements (thesis 3.2.1) against closed forms, true azimuths and an exact geodesic walk."""

from __future__ import annotations

import json
import math

import affine
import cv2
import numpy as np
import pyproj
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seacam.terrain import Dsm, read_dsm
from seacam.terrain.skyline_cache import SkylineElementsCache
from seacam.terrain.skyline_elements import (
    SkylineConfig,
    profile_nodes,
    skyline_elements,
)
from seacam.cli import main
from seacam.errors import BadInputError
from seacam.geometry import (
    GEOD,
    crs_to_geodetic,
    effective_radius_m,
    geodetic_to_crs,
    horizon_dip_rad,
    horizon_distance_m,
    local_radius_m,
    relative_elevation_m,
    sphere_point_ned,
)
from seacam.geometry.geodesy import transformer

ATOL_RAD = 1e-9          # exact formulas against each other
APPROX_ATOL_DEG = 2e-4   # eq. 3.1 over the ground distance: ignores the (1 + h / R) horizontal spread
ATOL_M = 1e-3
K0_UTM = 0.9996          # scale on the central meridian


def grid_around(lat, lon, half_cells, cell_m, crs="EPSG:25833"):
    """An all-sea Dsm whose centre cell (half_cells, half_cells) holds the camera."""
    x, y = geodetic_to_crs(lat, lon, crs)
    n = 2 * half_cells + 1
    transform = affine.Affine(cell_m, 0, float(x) - (half_cells + 0.5) * cell_m, 0, -cell_m,
                              float(y) + (half_cells + 0.5) * cell_m)
    return np.zeros((n, n), np.float32), transform, pyproj.CRS.from_user_input(crs)


def exact_elevation(distance_m, height_m, alt_m, lat_deg, refraction):
    """Apparent elevation of a point on the effective sphere, through geometry.sphere_point_ned."""
    r = effective_radius_m(local_radius_m(lat_deg), refraction)
    point = sphere_point_ned(distance_m, 0.0, height_m, r) - np.array([0.0, 0.0, -alt_m])
    return math.atan2(-point[2], math.hypot(point[0], point[1]))


def test_tower_on_the_sea_closed_form():
    # on the central meridian of UTM 33 (15 E) grid north is true north and k = 0.9996
    lat, lon, alt, tower_m, rows_north = 69.0, 15.0, 25.0, 300.0, 160
    heights, transform, crs = grid_around(lat, lon, 200, 50.0)
    heights[200 - rows_north - 2:200 - rows_north + 1, 199:202] = tower_m
    dsm = Dsm(heights, transform, crs, surface="bilinear")
    for k in (0.0, 0.13):
        elements = skyline_elements(dsm, lat, lon, alt, SkylineConfig(n_lines=2000, refraction=k))
        north = elements.azimuth_rad == 0.0
        assert north.sum() == 1 and not elements.is_sea_horizon[north][0]
        d = float(elements.ground_distance_m[north][0])
        assert d == pytest.approx(rows_north * 50.0 / K0_UTM, abs=ATOL_M)
        assert float(elements.height_m[north][0]) == pytest.approx(tower_m, abs=ATOL_M)
        el = float(elements.elevation_rad[north][0])
        assert el == pytest.approx(exact_elevation(d, tower_m, alt, lat, k), abs=ATOL_RAD)
        # eq. 3.1: atan2(h - alt - drop, d), drop = (R + alt) / cos(gamma) - R - alt
        radius = local_radius_m(lat)
        rel = relative_elevation_m(tower_m, alt, d, radius, k)
        assert math.degrees(el) == pytest.approx(math.degrees(math.atan2(rel, d)), abs=APPROX_ATOL_DEG)
        # elsewhere only the sea horizon
        assert elements.is_sea_horizon[np.abs(elements.azimuth_rad - math.pi) < 1].all()


@settings(max_examples=25, deadline=None)
@given(rows_north=st.integers(10, 190), tower_m=st.floats(5.0, 1500.0), alt_m=st.floats(1.0, 400.0),
       refraction=st.sampled_from([0.0, 0.13, 0.25]))
def test_tower_elevation_property(rows_north, tower_m, alt_m, refraction):
    """Any tower on the sea: the element in its azimuth is its top, at the exact elevation.

    The top is a plateau two cells deep: seen from below, its near edge is the highest
    line of sight; seen from above, its far edge."""
    lat, lon = 69.0, 15.0
    tower_m = float(np.float32(tower_m))  # as the grid stores it
    heights, transform, crs = grid_around(lat, lon, 200, 50.0)
    heights[200 - rows_north - 1:200 - rows_north + 1, 199:202] = tower_m
    elements = skyline_elements(Dsm(heights, transform, crs, surface="bilinear"), lat, lon, alt_m,
                                SkylineConfig(n_lines=8, refraction=refraction))
    near, far = rows_north * 50.0 / K0_UTM, (rows_north + 1) * 50.0 / K0_UTM
    el, d = max((exact_elevation(x, tower_m, alt_m, lat, refraction), x) for x in (near, far))
    dip = horizon_dip_rad(alt_m, local_radius_m(lat), refraction)
    if el > -dip:
        assert not elements.is_sea_horizon[0]
        assert elements.elevation_rad[0] == pytest.approx(el, abs=ATOL_RAD)
        assert elements.ground_distance_m[0] == pytest.approx(d, abs=ATOL_M)
    else:  # a tower sunk below the sea horizon (far, low, seen from high up)
        assert elements.is_sea_horizon[0] and elements.elevation_rad[0] == -dip


def test_open_sea_is_exactly_the_sea_horizon():
    lat, lon, alt = 68.5, 14.0, 120.0
    dsm = Dsm(*grid_around(lat, lon, 100, 100.0), surface="bilinear")
    for k in (0.0, 0.13):
        elements = skyline_elements(dsm, lat, lon, alt, SkylineConfig(n_lines=360, refraction=k))
        radius = local_radius_m(lat)
        assert elements.is_sea_horizon.all()
        np.testing.assert_array_equal(elements.elevation_rad, -horizon_dip_rad(alt, radius, k))
        np.testing.assert_allclose(elements.ground_distance_m, horizon_distance_m(alt, radius, k), rtol=1e-12)
        assert (elements.height_m == 0).all()
        # the direction vectors point at the dip, all around
        directions = elements.directions_ned()
        np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0, atol=1e-12)
        np.testing.assert_allclose(np.arcsin(directions[:, 2]), horizon_dip_rad(alt, radius, k), atol=1e-12)
        # the sea-horizon points lie at the horizon distance in their azimuth
        _, _, dist = GEOD.inv(np.full(360, lon), np.full(360, lat), elements.element_lon_deg,
                              elements.element_lat_deg)
        np.testing.assert_allclose(dist, elements.ground_distance_m, rtol=1e-9)


@pytest.mark.parametrize("hill_m, expect_hill", [(100.0, True), (30.0, False)])
def test_greatest_angle_not_greatest_height(hill_m, expect_hill):
    # a low hill 2 km north and a 600 m mountain 20 km north, camera 20 m up
    lat, lon, alt = 69.0, 15.0, 20.0
    heights, transform, crs = grid_around(lat, lon, 450, 50.0)
    heights[450 - 40, 448:453] = hill_m
    heights[450 - 400, 440:461] = 600.0
    elements = skyline_elements(Dsm(heights, transform, crs, surface="bilinear"), lat, lon, alt, SkylineConfig(n_lines=720))
    north = int(np.argmin(np.abs(elements.azimuth_rad)))
    assert elements.height_m[north] == pytest.approx(hill_m if expect_hill else 600.0)
    assert elements.ground_distance_m[north] == pytest.approx((2000.0 if expect_hill else 20000.0) / K0_UTM,
                                                               abs=ATOL_M)
    hill = exact_elevation(2000.0 / K0_UTM, hill_m, alt, lat, 0.13)
    mountain = exact_elevation(20000.0 / K0_UTM, 600.0, alt, lat, 0.13)
    assert (hill > mountain) == expect_hill
    assert elements.elevation_rad[north] == pytest.approx(max(hill, mountain), abs=ATOL_RAD)


def cone_dsm(lat, lon, offset_east_m, offset_north_m, cell_m=50.0, half=260):
    """A 900 m cone (1.2 km radius) at a grid offset from a camera at sea."""
    heights, transform, crs = grid_around(lat, lon, half, cell_m)
    rows, cols = np.mgrid[0:heights.shape[0], 0:heights.shape[1]]
    pr, pc = half - offset_north_m / cell_m, half + offset_east_m / cell_m
    radius = np.hypot(rows - pr, cols - pc) * cell_m
    heights[:] = np.maximum(0.0, 900.0 * (1.0 - radius / 1200.0))
    dsm = Dsm(heights, transform, crs, surface="bilinear")
    peak_x, peak_y = dsm.xy_of(pr, pc)
    return dsm, crs_to_geodetic(peak_x, peak_y, crs)


@pytest.mark.parametrize("path, atol_deg", [("geodesic", 0.006), ("grid", 0.008)])
def test_true_azimuth_corrects_meridian_convergence(path, atol_deg):
    # 70 N, 21 E in UTM 33: grid north is ~5.6 deg off true north
    lat, lon = 70.0, 21.0
    convergence = pyproj.Proj("EPSG:25833").get_factors(lon, lat).meridian_convergence
    assert 5.5 < convergence < 5.8
    dsm, (peak_lat, peak_lon) = cone_dsm(lat, lon, 6000.0, 8000.0)
    n = 36000  # 0.01 deg between profiles
    elements = skyline_elements(dsm, lat, lon, 10.0, SkylineConfig(n_lines=n, path=path))
    found = math.degrees(elements.azimuth_rad[np.argmax(elements.elevation_rad)])
    truth, _, distance = GEOD.inv(lon, lat, float(peak_lon), float(peak_lat))
    assert distance == pytest.approx(10000.0 / pyproj.Proj("EPSG:25833").get_factors(lon, lat).parallel_scale,
                                     rel=1e-3)
    assert found == pytest.approx(truth, abs=atol_deg)
    # the grid bearing alone would be convergence degrees off
    assert abs(math.degrees(math.atan2(6000.0, 8000.0)) - truth) > 5.0


def test_refraction_lifts_a_distant_ridge():
    lat, lon, alt = 69.0, 15.0, 10.0
    heights, transform, crs = grid_around(lat, lon, 420, 50.0)
    heights[420 - 400, :] = 500.0  # a ridge 20 km north
    dsm = Dsm(heights, transform, crs, surface="bilinear")
    lifted = {}
    for k in (0.0, 0.13):
        e = skyline_elements(dsm, lat, lon, alt, SkylineConfig(n_lines=4, refraction=k))
        lifted[k] = e.elevation_rad[0]
    d = 20000.0 / K0_UTM
    expected = exact_elevation(d, 500.0, alt, lat, 0.13) - exact_elevation(d, 500.0, alt, lat, 0.0)
    assert lifted[0.13] - lifted[0.0] == pytest.approx(expected, abs=ATOL_RAD)
    # ~ k d / (2 R): about 0.01 deg, as much as the precision sought
    assert math.degrees(expected) == pytest.approx(math.degrees(0.13 * d / (2 * local_radius_m(lat))), rel=0.02)
    assert 0.010 < math.degrees(expected) < 0.013


def test_drawing_distance_hides_far_terrain():
    lat, lon, alt = 69.0, 15.0, 10.0
    heights, transform, crs = grid_around(lat, lon, 420, 50.0)
    heights[420 - 400, :] = 500.0
    dsm = Dsm(heights, transform, crs, surface="bilinear")
    near = skyline_elements(dsm, lat, lon, alt, SkylineConfig(n_lines=8, max_distance_m=15000.0))
    assert near.is_sea_horizon.all()
    far = skyline_elements(dsm, lat, lon, alt, SkylineConfig(n_lines=8, max_distance_m=25000.0))
    assert not far.is_sea_horizon[0]


def test_cache_recomputes_only_after_moving():
    lat, lon = 70.0, 21.0
    dsm, _ = cone_dsm(lat, lon, 3000.0, 2000.0, half=120)
    cache = SkylineElementsCache(dsm, SkylineConfig(n_lines=360))
    first = cache.get(lat, lon, 50.0)
    assert cache.n_computed == 1
    nearest = float(first.ground_distance_m.min())
    assert cache.tolerance_m == pytest.approx(max(0.1, nearest * 3.5e-5))
    assert cache.get(lat, lon, 50.0) is first
    lon_b, lat_b, _ = GEOD.fwd(lon, lat, 90.0, 0.5 * cache.tolerance_m)
    assert cache.get(lat_b, lon_b, 50.0) is first and cache.n_computed == 1
    lon_c, lat_c, _ = GEOD.fwd(lon, lat, 90.0, 2.0 * cache.tolerance_m)
    moved = cache.get(lat_c, lon_c, 50.0)
    assert cache.n_computed == 2 and moved is not first
    cache.get(lat_c, lon_c, 50.0 + 3.0 * cache.tolerance_m)
    assert cache.n_computed == 3


def test_camera_below_the_surface_and_bad_config():
    lat, lon = 70.0, 21.0
    dsm, (peak_lat, peak_lon) = cone_dsm(lat, lon, 0.0, 0.0, half=60)
    with pytest.raises(BadInputError, match="alt_m"):
        skyline_elements(dsm, lat, lon, 100.0)
    with pytest.raises(BadInputError, match="n_lines"):
        SkylineConfig(n_lines=0)
    with pytest.raises(BadInputError, match="sampling"):
        SkylineConfig(sampling="cubic")


def _valid_window(dsm: Dsm) -> Dsm:
    """The largest all-valid window (a reprojected tile has nodata corners)."""
    v = np.isfinite(dsm.heights_m)
    r0, r1, c0, c1 = 0, v.shape[0], 0, v.shape[1]
    while not v[r0:r1, c0:c1].all():
        w = v[r0:r1, c0:c1]
        k = int(np.argmax([(~w[0]).sum(), (~w[-1]).sum(), (~w[:, 0]).sum(), (~w[:, -1]).sum()]))
        r0, r1, c0, c1 = r0 + (k == 0), r1 - (k == 1), c0 + (k == 2), c1 - (k == 3)
    t = dsm.transform
    return Dsm(dsm.heights_m[r0:r1, c0:c1], affine.Affine(t.a, 0, t.c + c0 * t.a, 0, t.e, t.f + r0 * t.e),
               dsm.crs, surface=dsm.surface)


@pytest.fixture(scope="module")
def tromso_zone33(real_data):
    """N69E018 in UTM 33 (central meridian 15 E: convergence ~3.5 deg, 150 km off the meridian)."""
    return _valid_window(read_dsm(real_data("dem", "N69E018.hgt"), target_crs="EPSG:32633"))


LAT_T, LON_T, ALT_T = 69.5919, 18.8214, 100.0  # Balsfjorden, mountains to 1,100 m around


def test_paths_against_the_exact_geodesic(tromso_zone33):
    """Each method's profile against Geod.fwd at the same distances (lateral offset = azimuth error)."""
    dsm = tromso_zone33
    azimuth = np.radians(np.arange(0.0, 360.0, 5.0))
    worst = {}
    for path in ("geodesic", "grid"):
        rows, cols, dist = profile_nodes(dsm, LAT_T, LON_T, azimuth, SkylineConfig(path=path))
        # the method's positions half-way between nodes (straight on the grid) ...
        mid_r, mid_c, mid_d = (0.5 * (a[:, 1:] + a[:, :-1]) for a in (rows, cols, dist))
        x, y = dsm.xy_of(mid_r, mid_c)
        # ... against the geodesic at the same distance
        lon, lat, _ = GEOD.fwd(np.full(mid_d.size, LON_T), np.full(mid_d.size, LAT_T),
                               np.repeat(np.degrees(azimuth), mid_d.shape[1]), mid_d.ravel())
        gx, gy = transformer("EPSG:4326", dsm.crs.to_wkt()).transform(lon, lat)
        offset = np.hypot(np.asarray(gx) - x.ravel(), np.asarray(gy) - y.ravel())
        worst[path] = float(np.degrees(np.max(offset / mid_d.ravel())))
    assert worst["geodesic"] < 1e-4          # polyline within centimetres of the geodesic
    # the arc-to-chord residual of a straight grid line: ~ kappa d / 2 with the geodesic's grid
    # curvature kappa ~ E / R^2 (E = 150 km off the meridian): 0.007 deg at 70 km
    assert 0.003 < worst["grid"] < 0.01


def test_elements_against_an_exact_geodesic_walk(tromso_zone33):
    """The fast kernel (both paths) against a dense walk along Geod.fwd, sampled bilinearly."""
    # rounded summits: the discrete max depends less on sample phase; the reference walks
    # the bilinear surface, so the DSM is drawn bilinear
    dsm = Dsm(cv2.GaussianBlur(tromso_zone33.heights_m, (0, 0), 1.5), tromso_zone33.transform,
              tromso_zone33.crs, surface="bilinear")
    n, step = 72, 0.1
    azimuth = np.arange(n) * 2 * math.pi / n
    r = effective_radius_m(local_radius_m(LAT_T), 0.13)
    d = np.arange(1, int(70000.0 / (step * dsm.cell_size_m))) * step * dsm.cell_size_m
    reference = np.full(n, -np.inf)
    to_grid = transformer("EPSG:4326", dsm.crs.to_wkt())
    for i, a in enumerate(azimuth):
        lon, lat, _ = GEOD.fwd(np.full(d.size, LON_T), np.full(d.size, LAT_T), np.full(d.size, math.degrees(a)), d)
        x, y = to_grid.transform(lon, lat)
        h = dsm.sample_bilinear(np.asarray(x), np.asarray(y))
        inside = np.isfinite(h)
        h = h[: np.argmin(inside) if not inside.all() else None]
        g = d[: len(h)] / r
        reference[i] = np.max(np.arctan2((r + h) * np.cos(g) - (r + ALT_T), (r + h) * np.sin(g)))
    for path in ("geodesic", "grid"):
        e = skyline_elements(dsm, LAT_T, LON_T, ALT_T, SkylineConfig(n_lines=n, step_cells=step, path=path))
        land = ~e.is_sea_horizon
        assert land.sum() > 40
        diff_deg = np.degrees(e.elevation_rad - reference)[land]
        # the differences are the samples' phase along ~100 m cells, not the path
        assert np.abs(diff_deg).max() < 0.005
        assert abs(diff_deg.mean()) < 3e-4
        # the element found lies in its nominal true azimuth (exactly for the geodesic path)
        true_az, _, true_d = GEOD.inv(np.full(land.sum(), LON_T), np.full(land.sum(), LAT_T),
                                      e.element_lon_deg[land], e.element_lat_deg[land])
        az_err = np.abs(np.mod(true_az - np.degrees(e.azimuth_rad[land]) + 180.0, 360.0) - 180.0)
        assert az_err.max() < (1e-3 if path == "geodesic" else 0.005)
        np.testing.assert_allclose(e.ground_distance_m[land], true_d, rtol=2e-5)


def test_cli_skyline_elements_end_to_end(real_data, tmp_path, capsys):
    out = tmp_path / "elements.csv"
    plot = tmp_path / "elements.png"
    args = ["attitude", "skyline-elements", "--dsm", str(real_data("dem", "N69E018.hgt")),
            "--position", f"{LAT_T},{LON_T},{ALT_T}", "--out", str(out), "--n-lines", "720", "--plot",
            str(plot), "--json"]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["n_lines"] == 720 and summary["dsm_crs"] == "EPSG:32634"
    lines = out.read_text().splitlines()
    assert lines[0] == "azimuth_deg,elevation_deg,distance_m,height_m,lat_deg,lon_deg,is_sea_horizon"
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table.shape == (720, 7) and np.isfinite(table).all()
    np.testing.assert_allclose(table[:, 0], np.arange(720) * 0.5, atol=1e-9)
    assert 5.0 < table[:, 1].max() < 15.0 and summary["elevation_max_deg"] == pytest.approx(table[:, 1].max())
    assert plot.stat().st_size > 10000
    assert main(args) == 2  # exists, no --force
    assert main(args + ["--force"]) == 0
    bad = ["attitude", "skyline-elements", "--dsm", str(real_data("dem", "N69E018.hgt")),
           "--position", "69.6,18.8", "--out", str(tmp_path / "x.csv")]
    assert main(bad) == 2


def test_cli_dsm_surface_option(real_data, tmp_path, capsys):
    # The SRTM tile's heights are points: drawn as a spline by default, as stored on request;
    # the spline's crests stand higher (it rises between posts where bilinear cannot).
    base = ["attitude", "skyline-elements", "--dsm", str(real_data("dem", "N69E018.hgt")),
            "--position", f"{LAT_T},{LON_T},{ALT_T}", "--n-lines", "720", "--json"]
    tables = {}
    for surface in ("auto", "bilinear"):
        out = tmp_path / f"{surface}.csv"
        assert main(base + ["--out", str(out), "--dsm-surface", surface]) == 0
        summary = json.loads(capsys.readouterr().out)
        assert summary["dsm_surface"] == ("point" if surface == "auto" else "bilinear")
        tables[surface] = np.loadtxt(out, delimiter=",", skiprows=1)
    land = (tables["auto"][:, 6] == 0) & (tables["bilinear"][:, 6] == 0)
    assert np.mean(tables["auto"][land, 1] - tables["bilinear"][land, 1]) > 0.0
    assert main(base + ["--out", str(tmp_path / "x.csv"), "--dsm-surface", "cubic"]) == 2
    assert "--dsm-surface: must be one of auto, area, point, bilinear" in capsys.readouterr().err
