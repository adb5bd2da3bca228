"""The skyline photo renderer: its true skyline against the exact skyline elements and the image."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

from seacam.terrain import generate_dsm, write_dsm
from seacam.terrain.skyline_elements import SkylineConfig, skyline_elements
from seacam.cli import main
from seacam.errors import BadInputError
from seacam.geometry import CameraSpec, Distortion, Intrinsics, camera_attitude, crs_to_geodetic, parse_camera
from seacam.geometry.camera import Camera
from seacam.sim import SensorModel, SkylineRenderer, SkylineScene, render_skyline_photo, skyline_rows

EDGE_MEDIAN_PX = 0.1    # the image's sky/terrain edge against the true skyline rows
EDGE_P95_PX = 0.35
HORIZON_ATOL_PX = 0.02  # sea horizon: rows against Camera.horizon_pixels
ATOL_RAD = 1e-12

# a plain scene: the edge is a clean step between two known brightnesses
PLAIN = SkylineScene(haze_per_km=0.0, shading=0.0, texture=0.0, terrain_brightness=0.2,
                     sky_horizon_brightness=0.8, sky_zenith_brightness=0.8, sea_brightness=0.2)
IDEAL = SensorModel(noise_std=0.0, blur_sigma_px=0.0)
SPEC = CameraSpec("test 960x720", Intrinsics(3000.0, 3000.0, 479.5, 359.5, 960, 720), Distortion(), "<test>")


@pytest.fixture(scope="module")
def coast():
    """Mountains to 300 m around a bay of 1.5 km radius, camera in the middle of the bay."""
    dsm = generate_dsm(600, 10.0, seed=11, max_height_m=300.0, sea_radius_m=1500.0)
    x, y = dsm.xy_of(299.5, 299.5)
    lat, lon = crs_to_geodetic(x, y, dsm.crs)
    return dsm, float(lat), float(lon)


def edge_rows(radiance: np.ndarray, truth: np.ndarray, dark: float, bright: float) -> np.ndarray:
    """Per column, the sub-pixel row where the image crosses the mid grey near the true row."""
    mid = 0.5 * (dark + bright)
    found = np.full(radiance.shape[1], np.nan)
    for column in np.flatnonzero(np.isfinite(truth)):
        r0 = int(round(truth[column]))
        if r0 < 3 or r0 > radiance.shape[0] - 4:
            continue
        values = radiance[r0 - 3:r0 + 4, column].astype(float) - mid
        crossing = np.flatnonzero((values[:-1] > 0) & (values[1:] <= 0))
        if len(crossing) == 1:
            k = crossing[0]
            found[column] = r0 - 3 + k + values[k] / (values[k] - values[k + 1])
    return found


@pytest.mark.parametrize("k1, roll_deg, yaw_deg", [(0.0, 0.0, 130.0), (-0.15, 4.0, 130.0), (0.0, -2.0, 0.3)])
def test_image_edge_is_the_true_skyline(coast, k1, roll_deg, yaw_deg):
    dsm, lat, lon = coast
    spec = SPEC if not k1 else CameraSpec(SPEC.name, SPEC.intrinsics, Distortion(k1=k1), "<test>")
    # yaw 0.3: the view spans true north, where azimuths wrap from 2 pi to 0
    camera = Camera.from_pose(spec, lat, lon, 30.0, camera_attitude(yaw_deg, 6.0, roll_deg))
    photo = SkylineRenderer(dsm, PLAIN).render(camera, IDEAL, keep_radiance=True)
    assert photo.image.shape == (720, 960) and photo.image.dtype == np.uint8
    visible = np.isfinite(photo.skyline_rows)
    assert visible.mean() > 0.9 and not photo.elements.is_sea_horizon.all()
    # the renderer's column maxima are exactly the skyline elements in those azimuths
    elements = skyline_elements(dsm, lat, lon, 30.0, SkylineConfig(refraction=camera.refraction),
                                azimuth_rad=photo.elements.azimuth_rad)
    np.testing.assert_allclose(photo.elements.elevation_rad, elements.elevation_rad, atol=ATOL_RAD)
    # the image shows them where the true camera projects them
    np.testing.assert_allclose(photo.skyline_rows, skyline_rows(camera, elements), atol=1e-9)
    found = edge_rows(photo.radiance, photo.skyline_rows, 0.2, 0.8)
    error = (found - photo.skyline_rows)[np.isfinite(found)]
    assert len(error) > 0.7 * visible.sum()
    assert np.median(np.abs(error)) < EDGE_MEDIAN_PX
    assert np.percentile(np.abs(error), 95) < EDGE_P95_PX
    if k1:  # the distortion is really in the image: an ideal lens would put the skyline elsewhere
        ideal = skyline_rows(camera.with_spec(SPEC), elements)
        assert np.nanmax(np.abs(ideal - photo.skyline_rows)) > 1.0


def test_open_sea_renders_the_sea_horizon():
    dsm = generate_dsm(200, 50.0, open_sea=True)
    x, y = dsm.xy_of(100, 100)
    lat, lon = (float(v) for v in crs_to_geodetic(x, y, dsm.crs))
    camera = Camera.from_pose(SPEC, lat, lon, 150.0, camera_attitude(40.0, -0.2, 3.0))
    photo = render_skyline_photo(dsm, camera, PLAIN, IDEAL)
    assert photo.elements.is_sea_horizon.all()
    horizon = camera.horizon_pixels(20000)
    columns = np.arange(960)
    inside = (columns >= horizon[0, 0]) & (columns <= horizon[-1, 0])
    assert inside.sum() > 950
    expected = np.interp(columns[inside], horizon[:, 0], horizon[:, 1])
    np.testing.assert_allclose(photo.skyline_rows[inside], expected, atol=HORIZON_ATOL_PX)
    # roll positive: the camera's right side goes down, so the horizon's right end rises
    assert photo.skyline_rows[0] - photo.skyline_rows[-1] == pytest.approx(959 * math.tan(math.radians(3.0)), rel=0.01)
    radiance = SkylineRenderer(dsm, PLAIN).render(camera, IDEAL, keep_radiance=True).radiance
    found = edge_rows(radiance, photo.skyline_rows, 0.2, 0.8)
    assert np.nanmedian(np.abs(found - photo.skyline_rows)) < EDGE_MEDIAN_PX


def test_haze_fades_distant_terrain_towards_the_sky(coast):
    dsm, lat, lon = coast
    camera = Camera.from_pose(SPEC, lat, lon, 30.0, camera_attitude(130.0, 6.0, 0.0))
    clear = SkylineRenderer(dsm, PLAIN).render(camera, IDEAL, keep_radiance=True).radiance
    hazy_scene = SkylineScene(**{**PLAIN.__dict__, "haze_per_km": 0.5})
    hazy = SkylineRenderer(dsm, hazy_scene).render(camera, IDEAL, keep_radiance=True).radiance
    sky = clear < 0.5
    # the sky is unchanged, terrain is brighter (closer to the sky's 0.8) but still below it
    np.testing.assert_allclose(hazy[np.abs(clear - 0.8) < 1e-6], 0.8, atol=1e-6)
    terrain = clear < 0.21
    assert (hazy[terrain] > 0.2 + 1e-3).mean() > 0.99 and hazy[terrain].max() < 0.8
    assert sky.any()


def test_renders_are_deterministic_and_noisy_as_asked(coast):
    dsm, lat, lon = coast
    camera = Camera.from_pose(SPEC, lat, lon, 30.0, camera_attitude(130.0, 6.0, 0.0))
    renderer = SkylineRenderer(dsm)
    sensor = SensorModel(noise_std=3.0, blur_sigma_px=1.0)
    a = renderer.render(camera, sensor, np.random.default_rng(5)).image
    b = renderer.render(camera, sensor, np.random.default_rng(5)).image
    c = renderer.render(camera, sensor, np.random.default_rng(6)).image
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    # two noise draws of the same scene differ by sqrt(2) x the noise
    assert np.std(a.astype(float) - c.astype(float)) == pytest.approx(3.0 * math.sqrt(2), rel=0.05)


def test_views_of_the_zenith_are_refused(coast):
    dsm, lat, lon = coast
    camera = Camera.from_pose(SPEC, lat, lon, 30.0, camera_attitude(0.0, 88.0, 0.0))
    with pytest.raises(BadInputError, match="zenith"):
        render_skyline_photo(dsm, camera)


def test_cli_sim_skyline_end_to_end(coast, tmp_path, capsys):
    dsm, lat, lon = coast
    dsm_path = write_dsm(dsm, tmp_path / "coast.tif")
    camera_toml = tmp_path / "cam.toml"
    camera_toml.write_text('name = "small"\nwidth_px = 640\nheight_px = 480\nfx_px = 2000.0\nfy_px = 2000.0\n')
    out = tmp_path / "photo.png"
    args = ["sim", "skyline", "--dsm", str(dsm_path), "--camera", str(camera_toml), "--position",
            f"{lat},{lon},30", "--attitude-deg", "130,6,-2", "--out", str(out), "--seed", "3", "--k1",
            "-0.05", "--json"]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    image = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
    assert image.shape == (480, 640) and image.dtype == np.uint8
    truth = json.loads(out.with_suffix(".json").read_text())
    assert truth["yaw_deg"] == pytest.approx(130.0) and truth["roll_deg"] == pytest.approx(-2.0)
    assert truth["pitch_deg"] == pytest.approx(6.0) and truth["camera"]["k1"] == -0.05
    assert truth["lat_deg"] == pytest.approx(lat, abs=1e-9) and truth["alt_m"] == pytest.approx(30.0)
    rows = np.array([np.nan if r is None else r for r in truth["skyline_rows"]], dtype=float)
    assert len(rows) == 640 and np.isfinite(rows).sum() == summary["skyline_columns"] > 600
    # the truth matches a camera rebuilt from the sidecar
    spec = parse_camera(camera_toml.read_text() + "k1 = -0.05\n")
    rebuilt = Camera.from_pose(spec, truth["lat_deg"], truth["lon_deg"], truth["alt_m"],
                               camera_attitude(truth["yaw_deg"], truth["pitch_deg"], truth["roll_deg"]))
    elements = skyline_elements(dsm, lat, lon, 30.0, azimuth_rad=np.linspace(1.9, 2.65, 4000))
    # other azimuths than the renderer's: equal but where a summit falls between them
    difference = np.abs(rows - skyline_rows(rebuilt, elements))
    assert np.nanmedian(difference) < 0.02 and np.nanmax(difference) < 1.0
    assert main(args) == 2  # exists, no --force
    assert main(args + ["--force"]) == 0
    bad = args[:-1] + ["--force"]
    bad[bad.index("--attitude-deg") + 1] = "130,6"
    assert main(bad) == 2
    far = args + ["--force"]
    far[far.index("--position") + 1] = "60,10,30"
    assert main(far) == 2
