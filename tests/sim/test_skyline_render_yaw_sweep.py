"""Skyline photos in every heading: no gap between sky and terrain where the DSM ends in nodata.

Regression: on a reprojected SRTM tile (NaN wedges beyond the tile's rotated edges) the
renderer took the skyline element's height from one cell and its radiance from the cell
beyond the row/column of centres it lies on; beyond the data's edge that radiance was NaN,
which filled the panorama between the skyline and the next terrain and came out as
pure-black pixels (uint8 0) in about half the columns looking towards the tile's edge.
"""

from __future__ import annotations

import numpy as np
import pytest

from seacam.terrain import Dsm, generate_dsm, read_dsm
from seacam.geometry import CameraSpec, camera_attitude, crs_to_geodetic, load_camera
from seacam.geometry.camera import Camera
from seacam.sim import SensorModel, SkylineRenderer, SkylineScene

SITE = (69.5919, 18.8214, 100.0)  # lat deg, lon deg, alt m: near the tile's east edge
YAWS_DEG = np.arange(0.0, 360.0, 15.0)

# the image's first sky/terrain edge from the top against the true rows; the resampled
# 0.5 px panorama leaves a +-0.25 px pattern with the edge's sub-pixel phase, whose median
# over a nearly level horizon (slowly varying phase) reaches ~0.2 px
EDGE_MEDIAN_PX = 0.25
EDGE_MAX_PX = 1.0      # ... in columns where the skyline is not steep
STEEP_PX_PER_COLUMN = 1.0  # steeper, a column's row straddles the slope; not compared there

# a plain scene: sky 0.8 above terrain and sea 0.2, the edge is a clean step
PLAIN = SkylineScene(haze_per_km=0.0, shading=0.0, texture=0.0, terrain_brightness=0.2,
                     sky_horizon_brightness=0.8, sky_zenith_brightness=0.8, sea_brightness=0.2)
IDEAL = SensorModel(noise_std=0.0, blur_sigma_px=0.0)


def small_camera() -> CameraSpec:
    """The issue's camera (flir-cm3-kowa-8.5mm, 2048 x 1536) at a quarter of its resolution."""
    spec = load_camera("flir-cm3-kowa-8.5mm")
    return CameraSpec(spec.name + " /4", spec.intrinsics.scaled(0.25), spec.distortion, spec.source)


def sky_edge_rows(radiance: np.ndarray, level: float) -> np.ndarray:
    """Per column, the sub-pixel row where the image first drops below ``level`` from the top
    (pixel centres at integer rows; NaN where it never does or already does at the top row).
    Anything that is not sky between the sky and the terrain moves this edge up."""
    below = ~(radiance >= level)  # NaN counts as not sky
    first = np.argmax(below, axis=0)
    out = np.full(radiance.shape[1], np.nan)
    columns = np.flatnonzero(below.any(axis=0) & (first > 0))
    above = radiance[first[columns] - 1, columns]
    at = radiance[first[columns], columns]
    out[columns] = first[columns] - 1 + (above - level) / (above - at)
    return out


def edge_errors(photo) -> np.ndarray:
    """Image edge minus true row in the columns where the true skyline is inside the image
    (away from its top and bottom rows) and not steep."""
    truth = photo.skyline_rows
    found = sky_edge_rows(photo.radiance, 0.5)
    slope = np.abs(np.gradient(truth))
    height = photo.radiance.shape[0]
    keep = np.isfinite(truth) & (truth > 2) & (truth < height - 3) & (slope < STEEP_PX_PER_COLUMN)
    return (found - truth)[keep]


def assert_clean(photo, where: str):
    radiance = photo.radiance
    gaps = ~np.isfinite(radiance)
    assert not gaps.any(), (f"{where}: {gaps.sum()} undefined pixels in "
                            f"{gaps.any(axis=0).sum()} columns")
    visible = np.isfinite(photo.skyline_rows)
    assert visible.mean() > 0.9, where
    error = edge_errors(photo)
    assert len(error) > 0.5 * visible.sum(), where
    assert np.isfinite(error).all(), where
    assert np.median(np.abs(error)) < EDGE_MEDIAN_PX, f"{where}: median {np.median(np.abs(error)):.3f} px"
    assert np.abs(error).max() < EDGE_MAX_PX, f"{where}: max {np.abs(error).max():.3f} px"


@pytest.fixture(scope="module")
def tile(real_data):
    dsm = read_dsm(real_data("dem", "N69E018.hgt"))
    assert np.isnan(dsm.heights_m).any()  # the reprojected tile's edges: what this test is about
    return dsm


def test_real_tile_every_heading_has_no_gap_and_the_true_edge(tile):
    renderer = SkylineRenderer(tile, PLAIN)
    spec = small_camera()
    for yaw in YAWS_DEG:
        camera = Camera.from_pose(spec, *SITE, camera_attitude(yaw, 1.0, 0.5))
        photo = renderer.render(camera, IDEAL, keep_radiance=True)
        assert_clean(photo, f"yaw {yaw:g} deg")


@pytest.mark.parametrize("yaw_deg", [60.0, 120.0])
def test_reported_views_have_no_black_pixels(tile, yaw_deg):
    # the report's scene and pose (default scene: shaded, textured, hazy terrain)
    camera = Camera.from_pose(small_camera(), *SITE, camera_attitude(yaw_deg, 1.0, 0.5))
    photo = SkylineRenderer(tile).render(camera, IDEAL, keep_radiance=True)
    assert np.isfinite(photo.radiance).all()
    assert photo.image.min() > 0
    # the darkest image pixel is terrain or sea radiance, not an undefined one
    assert photo.image.min() >= np.floor(255 * np.nanmin(photo.radiance))


def test_generated_dsm_cut_by_nodata_across_its_mountains():
    """A DSM whose data end on an oblique line (like a reprojected tile's edge) across
    rising terrain: the skyline lies on the edge of the data in every heading towards it."""
    dsm = generate_dsm(700, 10.0, seed=1, max_height_m=400.0, sea_radius_m=1200.0, land_fraction=0.9)
    rows, cols = np.mgrid[0:700, 0:700]
    heights = dsm.heights_m.copy()
    cut = rows + 0.37 * cols > 700  # data end ~2 km south to south-east of the camera
    heights[cut] = np.nan
    cut_dsm = Dsm(heights, dsm.transform, dsm.crs, dsm.source + " cut", surface=dsm.surface)
    x, y = cut_dsm.xy_of(349.5, 349.5)
    lat, lon = (float(v) for v in crs_to_geodetic(x, y, cut_dsm.crs))
    renderer = SkylineRenderer(cut_dsm, PLAIN)
    spec = small_camera()
    on_the_edge = 0
    for yaw in YAWS_DEG:
        camera = Camera.from_pose(spec, lat, lon, 30.0, camera_attitude(yaw, 2.0, -0.5))
        photo = renderer.render(camera, IDEAL, keep_radiance=True)
        assert_clean(photo, f"yaw {yaw:g} deg")
        on_the_edge += _elements_on_the_data_edge(cut_dsm, photo.elements)
    assert on_the_edge > 500  # the case is really exercised


def _elements_on_the_data_edge(dsm: Dsm, elements) -> int:
    """How many land elements touch a nodata cell (within one cell)."""
    from seacam.geometry import geodetic_to_crs

    land = ~elements.is_sea_horizon
    x, y = geodetic_to_crs(elements.element_lat_deg[land], elements.element_lon_deg[land], dsm.crs)
    row, col = dsm.rowcol_of(np.asarray(x), np.asarray(y))
    r0 = np.clip(np.floor(row).astype(int), 1, dsm.shape[0] - 3)
    c0 = np.clip(np.floor(col).astype(int), 1, dsm.shape[1] - 3)
    nan = ~np.isfinite(dsm.heights_m)
    near = np.zeros(len(r0), dtype=bool)
    for dr in range(-1, 3):
        for dc in range(-1, 3):
            near |= nan[r0 + dr, c0 + dc]
    return int(near.sum())
