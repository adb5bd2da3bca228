"""Sea renders checked against geometry and closed forms, not against themselves."""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import pytest
import shapely

from seacam.errors import BadInputError
from seacam.sim.render import SceneRenderer
from seacam.sim.scene_file import load_scene, parse_scene
from seacam.sim.sequence import render_sequence
from seacam.sim.truth import read_coco, read_frame_truth, rle_decode
from seacam.sim.waves import G, WaveField, WaveSpectrum, significant_height_m

THERMAL = """
name = "t"
frames = 3
seed = 3
[camera]
name = "flir-tau2-19mm"
render = "thermal"
blur_sigma_px = 0.0
netd_mk = 0.0
fixed_pattern_k = 0.0
ffc_interval_s = 0.0
exposure_ms = 0.0
[path]
altitude_m = 240.0
camera_attitude_deg = [0.0, -90.0, 0.0]
[sea]
wind_speed_mps = 3.0
[sky]
cloud_fraction = 0.0
"""


def quiet(scene):
    """The scene without sensor noise, blur or motion: the ideal image, quantised."""
    return dataclasses.replace(scene, sensor=dataclasses.replace(scene.sensor, noise_std=0.0, full_well_e=0.0,
                                                                 blur_sigma_px=0.0, rolling_shutter_s=0.0))


# ---------------------------------------------------------------------------- waves
@pytest.mark.parametrize("wind", [6.0, 10.0, 15.0])
def test_pierson_moskowitz_field_has_the_closed_form_significant_height(wind):
    # PM: Hs = 2 sqrt(alpha / beta) U^2 / g = 0.2092 U^2 / g
    field = WaveField(WaveSpectrum(wind), np.random.default_rng(1)).at(0.0)
    expected = 2.0 * np.sqrt(8.1e-3 / 0.74) * wind**2 / G
    assert significant_height_m(field.grid(0)) == pytest.approx(expected, rel=0.05)


def test_a_significant_height_asked_for_is_the_one_drawn():
    field = WaveField(WaveSpectrum(8.0, fetch_m=40e3, significant_height_m=1.3), np.random.default_rng(2)).at(5.0)
    assert significant_height_m(field.grid(0)) == pytest.approx(1.3, rel=0.05)
    calm = WaveField(WaveSpectrum(8.0, fetch_m=40e3, significant_height_m=0.3), np.random.default_rng(2)).at(5.0)
    assert significant_height_m(calm.grid(0)) == pytest.approx(0.3, rel=0.05)


# ---------------------------------------------------------------------------- coverage
def _outline_area_px(camera, corners_ne, foot_ned, height_m):
    """Independent silhouette of a box: union of its bottom, top and sides, projected."""
    bottom = np.column_stack([foot_ned[0] + corners_ne[:, 0], foot_ned[1] + corners_ne[:, 1],
                              np.full(len(corners_ne), foot_ned[2])])
    top = bottom - [0, 0, height_m]
    pb, pt = camera.project_ned(bottom), camera.project_ned(top)
    pieces = [shapely.Polygon(pb), shapely.Polygon(pt)]
    pieces += [shapely.Polygon([pb[i], pb[i - 1], pt[i - 1], pt[i]]).buffer(0) for i in range(len(pb))]
    return shapely.union_all(pieces).area


def test_rendered_area_of_an_object_is_its_projected_area():
    scene = quiet(parse_scene(THERMAL + "[[objects]]\nclass = 'pallet'\nnorth_m = 3.3\neast_m = -7.1\n"
                              "heading_deg = 27.0\n"))
    empty = dataclasses.replace(scene, objects=())
    with_object = SceneRenderer(scene).render(0).image.astype(float)
    without = SceneRenderer(empty).render(0).image.astype(float)
    frame = SceneRenderer(scene).render(0)
    difference = with_object - without
    contrast = difference.max()  # a pixel wholly inside the pallet
    assert contrast > 50  # counts: the pallet is 3 K warmer (emissivity 0.95 against the sea's 0.99)
    measured = difference.sum() / contrast
    camera = frame.camera
    h = np.radians(27.0)
    corners = np.array([[0.6, -0.4], [0.6, 0.4], [-0.6, 0.4], [-0.6, -0.4]]) @ np.array(
        [[np.cos(h), np.sin(h)], [-np.sin(h), np.cos(h)]])
    expected = _outline_area_px(camera, corners, frame.views[0].foot_ned, 0.14 * 0.4)
    # thesis 6.2.3: the pallet's 0.96 m^2 over (240 m / 1118 px)^2 ~ 20.8 px
    assert expected == pytest.approx(0.96 / (240.0 / camera.intrinsics.fx) ** 2, rel=0.03)
    assert measured == pytest.approx(expected, abs=0.5)


def test_a_06_m_buoy_at_240_m_is_28_px_across():
    scene = quiet(parse_scene(THERMAL + "[[objects]]\nclass = 'buoy'\nnorth_m = 0.0\neast_m = 0.0\n"))
    frame = SceneRenderer(scene).render(0)
    truth = read_truth_of(frame, scene)
    buoy = truth["objects"][0]
    assert buoy["smallest_dimension_px"] == pytest.approx(2.8, abs=0.05)  # thesis table 5.6
    assert buoy["area_px"] == pytest.approx(np.pi * 1.4**2, rel=0.03)


def read_truth_of(frame, scene):
    from seacam.sim.truth import frame_truth

    return frame_truth(scene, 0, frame, "x.png", "x_labels.png")


# ---------------------------------------------------------------------------- horizon
@pytest.mark.parametrize("roll", [0.0, 8.0])
def test_rendered_horizon_row_is_geometrys_horizon(roll):
    text = f"""
frames = 1
[camera]
name = "ir-640x480-7.5mm"
render = "visible"
exposure_ms = 0.0
[path]
altitude_m = 64.0
camera_attitude_deg = [{roll}, 0.0, 0.0]
[sea]
wind_speed_mps = 3.0
whitecaps = false
[haze]
visibility_km = 200.0
[sun]
elevation_deg = 30.0
azimuth_deg = 180.0
"""
    scene = quiet(parse_scene(text))
    frame = SceneRenderer(scene).render(0, motion=False)
    camera = frame.camera
    grey = frame.image.astype(float).mean(axis=2)
    horizon = camera.horizon_pixels(n_points=20000)
    columns = np.arange(20, camera.intrinsics.width - 20, 60)
    expected = np.interp(columns, horizon[:, 0], horizon[:, 1])
    window = 40  # rows searched either side (the near sea's waves have steps of their own)
    for u, v_true in zip(columns, expected):
        top = int(v_true) - window
        column = grey[top:top + 2 * window, u]
        # the sky-sea step: the pixel whose grey is between sky above and sea below
        v = top + int(np.argmax(np.abs(np.diff(column))))
        assert abs(v + 0.5 - v_true) <= 1.0, (u, v, v_true)


# ---------------------------------------------------------------------------- seeds
def test_same_seed_same_bytes_other_seed_other_bytes(tmp_path):
    scene = load_scene("thermal-flight")
    hashes = []
    for folder, seed in (("a", 1), ("b", 1), ("c", 2)):
        render_sequence(scene, tmp_path / folder, frames=2, seed=seed, progress=False)
        hashes.append([hashlib.sha256((tmp_path / folder / f"frame_00000{i}.png").read_bytes()).hexdigest()
                       for i in range(2)])
    assert hashes[0] == hashes[1]
    assert hashes[0][0] != hashes[2][0]


def test_a_stopped_render_resumes_and_repeats_no_frame(tmp_path):
    scene = load_scene("thermal-flight")
    first = render_sequence(scene, tmp_path, frames=2, progress=False)
    assert first.new == ["frame_000000.png", "frame_000001.png"] and first.resumed == 0
    before = (tmp_path / "frame_000001.png").stat().st_mtime_ns
    again = render_sequence(scene, tmp_path, frames=3, progress=False)
    assert again.new == ["frame_000002.png"] and again.resumed == 2
    assert (tmp_path / "frame_000001.png").stat().st_mtime_ns == before
    rows = again.records()
    assert [int(r["frame"]) for r in rows] == [0, 1, 2]
    for row in rows:  # the table's hashes are the files'
        assert row["image_sha256"] == hashlib.sha256((tmp_path / row["image"]).read_bytes()).hexdigest()
    with pytest.raises(BadInputError, match="--seed"):
        render_sequence(scene, tmp_path, frames=3, seed=99, progress=False)
    coco = read_coco(tmp_path / "coco.json")
    assert len(coco["images"]) == 3
    truth = read_frame_truth(tmp_path / "frame_000002.json")
    for obj in truth.objects:
        assert obj.mask.sum() == pytest.approx(obj["area_px"], abs=0.5 * len(obj["outline_px"]) + 2)


# ---------------------------------------------------------------------------- vibration
def _edge_rise_px(image, column, near_row):
    profile = image[near_row - 30:near_row + 30, column].astype(float)
    lo, hi = profile.min(), profile.max()
    normal = (profile - lo) / (hi - lo)
    if normal[0] > normal[-1]:
        normal = normal[::-1]
    rows = np.arange(len(normal), dtype=float)
    return np.interp(0.9, normal, rows) - np.interp(0.1, normal, rows)


def test_more_vibration_blurs_more_by_the_motion_during_the_exposure():
    rises, extents = [], []
    for name in ("vibration-5um", "vibration-40um"):
        scene = quiet(load_scene(name))
        frame = SceneRenderer(scene).render(0)
        # 50 Hz over 20 ms is one whole period: the image sweeps twice the amplitude (9 um pixels)
        extent = np.ptp(frame.motion_px[:, 1])
        assert extent == pytest.approx(2 * float(name.split("-")[1][:-2]) / 9.0, rel=0.02)
        boat = next(v for v in frame.views if v.obj.cls == "boat")
        umin, vmin, umax, vmax = boat.outline.bounds
        grey = frame.image.astype(float).mean(axis=2)
        u = int((umin + umax) / 2 - 0.15 * (umax - umin))
        rises.append(_edge_rise_px(grey, u, int(round(vmin))))
        extents.append(extent)
    assert rises[1] > rises[0] + 4.0
    # an edge swept sinusoidally over W rises 10-90 % in 0.95 W (the arcsine distribution)
    assert rises[1] == pytest.approx(0.95 * extents[1], abs=1.5)


# ---------------------------------------------------------------------------- thermal modes
def _two_gaussian_fit(values, iterations=200):
    """EM for a two-component Gaussian mixture: (weights, means, stds). The raw values are
    integers, so EM runs on the distinct values weighted by their counts (the same fit as
    over every pixel, a few hundred values instead of ~10^5)."""
    levels, counts = np.unique(values, return_counts=True)
    share = counts / counts.sum()
    lo, hi = np.percentile(values, [25, 75])
    mean = np.array([lo, hi], float)
    std = np.array([values.std(), values.std()]) / 2 + 1e-6
    weight = np.array([0.5, 0.5])
    for _ in range(iterations):
        density = weight / std * np.exp(-0.5 * ((levels[:, None] - mean) / std) ** 2)
        r = share[:, None] * density / density.sum(axis=1, keepdims=True)
        weight = r.sum(axis=0)
        mean = (r * levels[:, None]).sum(0) / weight
        std = np.sqrt((r * (levels[:, None] - mean) ** 2).sum(0) / weight) + 1e-6
    return weight, mean, std


def test_thermal_sea_background_has_two_modes_sky_reflected_and_emitted():
    clouds = THERMAL.replace("cloud_fraction = 0.0", "cloud_fraction = 0.5\ncloud_cell_m = 60.0").replace(
        "netd_mk = 0.0", "netd_mk = 50.0")
    for text, bimodal in ((clouds, True), (THERMAL.replace("netd_mk = 0.0", "netd_mk = 50.0"), False)):
        frame = SceneRenderer(parse_scene(text)).render(0)
        values = frame.image[frame.labels == 2].astype(float)
        weight, mean, std = _two_gaussian_fit(values)
        # Ashman's D > 2: two separated modes
        separation = abs(mean[1] - mean[0]) / np.sqrt((std[0] ** 2 + std[1] ** 2) / 2)
        if bimodal:
            assert separation > 3.0 and weight.min() > 0.1
        else:
            assert separation < 2.0 or weight.min() < 0.02


# ---------------------------------------------------------------------------- waves hide objects
def test_waves_hide_a_low_object_at_a_grazing_angle_but_not_from_above():
    grazing = """
frames = 40
frame_rate_hz = 2.0
[camera]
name = "flir-tau2-19mm"
render = "thermal"
[path]
altitude_m = 6.0
camera_attitude_deg = [0.0, -2.0, 0.0]
[sea]
wind_speed_mps = 12.0
[[objects]]
class = "person"
pose = "upright"
north_m = 150.0
east_m = 0.0
"""
    from seacam.sim.truth import frame_truth

    scene = quiet(parse_scene(grazing))
    renderer = SceneRenderer(scene)
    fractions = []
    for i in range(0, 40, 4):
        frame = renderer.render(i, motion=False)
        fractions += [o["visible_fraction"] for o in frame_truth(scene, i, frame, "x", "y")["objects"]]
    assert min(fractions) < 0.5  # behind a crest (12 m/s: Hs 3 m) for some of the time
    above = quiet(parse_scene(THERMAL.replace("wind_speed_mps = 3.0", "wind_speed_mps = 12.0")
                              + "[[objects]]\nclass = 'person'\npose = 'upright'\nnorth_m = 0.0\neast_m = 0.0\n"))
    frame = SceneRenderer(above).render(0, motion=False)
    assert frame_truth(above, 0, frame, "x", "y")["objects"][0]["visible_fraction"] == pytest.approx(1.0)


def test_window_rle_is_the_full_masks_rle():
    from seacam.sim.truth import rle_encode, rle_encode_window

    rng = np.random.default_rng(0)
    for _ in range(300):
        height, width = rng.integers(3, 30, 2)
        r0, c0 = rng.integers(0, height), rng.integers(0, width)
        h, w = rng.integers(1, height - r0 + 1), rng.integers(1, width - c0 + 1)
        window = rng.random((h, w)) < 0.5
        full = np.zeros((height, width), bool)
        full[r0:r0 + h, c0:c0 + w] = window
        assert rle_encode_window(window, r0, c0, height, width) == rle_encode(full)
        assert (rle_decode(rle_encode(full)) == full).all()


def test_rolling_shutter_row_shift_matches_opencv_remap():
    """The per-row bilinear shift (numba) against cv2.remap with the same maps (which
    rounds positions to 1/32 px): equal within that rounding, exact for whole pixels."""
    import cv2

    from seacam.sim.sensor import _shift_rows

    rng = np.random.default_rng(5)
    image = cv2.GaussianBlur(rng.random((120, 160, 3), dtype=np.float32), (0, 0), 2.0)
    shift = np.column_stack([np.linspace(-3.3, 2.7, 120), np.linspace(1.2, -4.6, 120)]).astype(np.float32)
    map_u = np.arange(160, dtype=np.float32)[None, :] + shift[:, 0:1]
    map_v = np.arange(120, dtype=np.float32)[:, None] + shift[:, 1:2] + np.zeros((1, 160), np.float32)
    expected = cv2.remap(image, map_u, map_v, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
    got = _shift_rows(image, shift)
    assert np.abs(got - expected).max() < 0.05 * float(np.ptp(image)) / 8
    whole = np.tile(np.array([[2.0, -3.0]], np.float32), (120, 1))
    padded = np.pad(image, ((3, 3), (3, 3), (0, 0)), mode="symmetric")
    np.testing.assert_array_equal(_shift_rows(image, whole), padded[0:120, 5:165])


def test_sensor_read_noise_is_gaussian_with_the_asked_std():
    """The read noise: mean 0, std as asked, Gaussian tails (kurtosis 3)."""
    from seacam.sim.sensor import SensorModel

    sensor = SensorModel(noise_std=6.0, blur_sigma_px=0.0, bit_depth=16)
    out = sensor.apply(np.full((400, 500), 0.5, np.float32), np.random.default_rng(3)).astype(np.float64)
    noise = out - 0.5 * sensor.full_scale
    std = 6.0 * sensor.full_scale / 255.0
    assert abs(noise.mean()) < 0.01 * std
    assert abs(noise.std() / std - 1.0) < 0.01
    assert abs(np.mean(noise**4) / noise.var() ** 2 - 3.0) < 0.05


def test_pixel_coverage_equals_shapely_intersection_areas():
    """The edge-accumulated coverage against shapely's area of each pixel square's
    intersection with the polygon: star polygons, holes, two parts, cut by the image edge."""
    import shapely

    from seacam.sim.sensor import pixel_coverage

    rng = np.random.default_rng(11)
    for k in range(60):
        n = int(rng.integers(3, 12))
        a, r = np.sort(rng.uniform(0, 2 * np.pi, n)), rng.uniform(0.3, 15, n)
        cx, cy = rng.uniform(-5, 70, 2)
        polygon = shapely.Polygon(np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])).buffer(0)
        if k % 3 == 0:
            polygon = polygon.difference(shapely.Point(cx, cy).buffer(0.2 * r.min()))
        if k % 5 == 0:
            polygon = shapely.union_all([polygon, shapely.box(cx + 20, cy, cx + 23.3, cy + 1.7)])
        r0, c0, got = pixel_coverage(polygon, 64, 48)
        if got.size == 0:
            continue
        vv, uu = np.mgrid[r0:r0 + got.shape[0], c0:c0 + got.shape[1]].astype(float)
        boxes = shapely.box(uu - 0.5, vv - 0.5, uu + 0.5, vv + 0.5)
        np.testing.assert_allclose(got, shapely.area(shapely.intersection(boxes, polygon)), atol=1e-6)


def test_wave_visibility_sampling_only_points_below_the_highest_crest_changes_nothing():
    """The waves in front of an object are sampled only where its line of sight is lower
    than the highest crest anywhere (WaveField.max_height_m): at a grazing angle, where
    crests do hide it, the mask is the one from every point of the line, and the bound
    lies above every sampled height."""
    from seacam.sim.frame import object_views, wave_visibility
    from seacam.sim.sensor import pixel_coverage

    low = (THERMAL.replace("altitude_m = 240.0", "altitude_m = 6.0").replace("[0.0, -90.0, 0.0]", "[0.0, -2.0, 0.0]")
           .replace("wind_speed_mps = 3.0", "wind_speed_mps = 12.0"))
    scene = quiet(parse_scene(low + "[[objects]]\nclass = 'boat'\nnorth_m = 120.0\neast_m = 0.0\n"))
    waves = SceneRenderer(scene).waves
    hidden_somewhere = False
    for t in (0.0, 1.3, 2.6):
        waves.at(t)
        camera = scene.camera_at(t)
        view = object_views(scene, camera, t, waves)[0]
        r0, c0, cov = pixel_coverage(view.outline, camera.intrinsics.width, camera.intrinsics.height)
        lean = wave_visibility(camera, waves, view, r0, c0, cov.shape)
        bound = waves.max_height_m()
        waves._max_height = (t, np.inf)  # every point a candidate: the brute force
        full = wave_visibility(camera, waves, view, r0, c0, cov.shape)
        np.testing.assert_array_equal(lean, full)
        hidden_somewhere |= bool((full == 0).any())
        north, east = np.random.default_rng(3).uniform(-500.0, 500.0, (2, 20000))
        assert waves.sample(north, east)[0].max() <= bound
    assert hidden_somewhere
