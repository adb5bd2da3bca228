"""The objects' raster (seacam.sim.frame): hulls, silhouettes, coverage windows and the
waves' visibility, checked against shapely and closed forms, not against themselves."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from seacam.sim.frame import convex_hull_px, object_views, wave_visibility, waves_visibility
from seacam.sim.render import SceneRenderer
from seacam.sim.scene_file import parse_scene
from seacam.sim.truth import frame_truth

NADIR = """
name = "raster"
frames = 3
seed = 4
[camera]
name = "flir-tau2-19mm"
render = "thermal"
blur_sigma_px = 0.0
netd_mk = 0.0
fixed_pattern_k = 0.0
ffc_interval_s = 0.0
exposure_ms = 0.0
[path]
altitude_m = ALTITUDE
camera_attitude_deg = [0.0, -90.0, 0.0]
attitude_noise_deg = [0.0, 0.0, 0.0]
[sea]
wind_speed_mps = 3.0
[sky]
cloud_fraction = 0.0
"""


def _scene(text: str):
    scene = parse_scene(text)
    return dataclasses.replace(scene, sensor=dataclasses.replace(scene.sensor, noise_std=0.0, full_well_e=0.0,
                                                                 blur_sigma_px=0.0, rolling_shutter_s=0.0))


def test_convex_hull_is_shapelys_hull():
    """Random point sets, some on an integer grid (repeated and collinear points): the
    same area and vertex count as GEOS's hull, clockwise as shapely's."""
    rng = np.random.default_rng(5)
    for k in range(200):
        points = rng.normal(size=(int(rng.integers(3, 400)), 2)) * rng.uniform(0.1, 300.0)
        if k % 3 == 0:
            points = np.round(points / 7.0)
        ours = convex_hull_px(points)
        truth = shapely.convex_hull(shapely.multipoints(points))
        if truth.geom_type != "Polygon":
            assert len(ours) < 3
            continue
        polygon = shapely.Polygon(ours)
        assert polygon.is_valid and not polygon.exterior.is_ccw
        assert len(ours) == len(truth.exterior.coords) - 1
        assert polygon.area == pytest.approx(truth.area, rel=1e-12)
        assert polygon.symmetric_difference(truth).area < 1e-9 * truth.area


def test_a_sphere_seen_from_above_covers_its_closed_form_disc():
    """A 6 m sphere (an oversized buoy, centre 1.5 m above the sea) 58.5 m below a nadir
    camera: its true outline is the circle of angular radius asin(r / D), f tan of it in
    pixels. The drawn silhouette is the hull of the sphere's sampled points, the 48-gon of
    its equator (0.29 % less area than its circle, whose image lies 0.13 % inside the true
    outline at this range): 0.55 % under the disc. A raster half a pixel off along the
    360 px outline would be 1.7 % off."""
    text = NADIR.replace("ALTITUDE", "60.0") + "[[objects]]\nclass = 'buoy'\nnorth_m = 0.0\neast_m = 0.0\n" \
                                               "diameter_m = 6.0\n"
    scene = _scene(text)
    camera = scene.camera_at(0.0, 0)
    view = object_views(scene, camera, 0.0)[0]
    r0, c0, coverage = view.coverage
    centre = view.foot_ned - [0.0, 0.0, 1.5]
    distance = float(np.linalg.norm(centre - camera.position_ned))
    radius_px = camera.intrinsics.fx * np.tan(np.arcsin(3.0 / distance))
    assert radius_px > 50  # many pixels: the rasterising, not the pixel grid, is measured
    assert coverage.sum() == pytest.approx(np.pi * radius_px**2 * (1 - 0.0055), rel=1e-3)


def test_every_objects_window_covers_its_outlines_area_and_its_parts_in_it():
    """The thesis objects at 240 m (a boat's hull, cabin and engine; a person's body and
    head): each union window sums to its outline's area (shapely), each part's window to
    its silhouette's, and the truth's visible fraction is 1 inside the image."""
    objects = "".join(f"[[objects]]\nclass = '{c}'\nnorth_m = {n}\neast_m = {e}\nheading_deg = {h}\n"
                      for c, n, e, h in (("boat", 10.0, -20.0, 33.0), ("person", -12.0, 8.0, 110.0),
                                         ("pallet", 5.0, 25.0, 200.0), ("buoy", -25.0, -15.0, 0.0)))
    scene = _scene(NADIR.replace("ALTITUDE", "240.0") + objects)
    renderer = SceneRenderer(scene)
    frame = renderer.render(0)
    assert sorted(v.obj.cls for v in frame.views) == ["boat", "buoy", "pallet", "person"]
    for view in frame.views:
        r0, c0, union = view.coverage
        assert union.sum() == pytest.approx(view.outline.area, rel=1e-5)
        assert len(view.part_coverage) == len(view.parts) == len(view.part_polygons)
        for (pr, pc, cov), polygon in zip(view.part_coverage, view.part_polygons):
            assert cov.sum() == pytest.approx(polygon.area, rel=1e-5)
            assert r0 <= pr and c0 <= pc and pr + cov.shape[0] <= r0 + union.shape[0]
    for record in frame_truth(scene, 0, frame, "x", "y")["objects"]:
        assert record["visible_fraction"] == pytest.approx(1.0, abs=1e-5)


def test_a_floating_objects_sea_outline_is_the_hull_of_its_parts():
    """The world outline of a boat (three parts) and a person (an ellipse and a head's
    waterline circle) is the convex hull of the union of its parts' outlines (shapely)."""
    from seacam.sim.objects import object_parts

    scene = _scene(NADIR.replace("ALTITUDE", "240.0") + "[[objects]]\nclass = 'boat'\nnorth_m = 3.0\neast_m = 4.0\n"
                   "heading_deg = 71.0\n[[objects]]\nclass = 'person'\nnorth_m = -5.0\neast_m = 2.0\n"
                   "pose = 'floating'\nheading_deg = 15.0\n")
    camera = scene.camera_at(0.0, 0)
    for view in object_views(scene, camera, 0.0):
        pieces = []
        for part in object_parts(view.obj, 0.0):
            if part.kind == "sphere":
                r_water = np.sqrt(part.radius_m**2 - part.height_m**2)
                centre = shapely.Point(view.obj.north_m + part.outline_m[0, 0], view.obj.east_m + part.outline_m[0, 1])
                pieces.append(centre.buffer(r_water, quad_segs=6))  # 24 vertices, as the outline's circle
            else:
                pieces.append(shapely.Polygon(part.outline_m + [view.obj.north_m, view.obj.east_m]))
        truth = shapely.union_all(pieces).convex_hull
        ours = shapely.Polygon(view.world_outline_ne)
        assert ours.symmetric_difference(truth).area < 1e-6 * truth.area


def test_all_objects_visibility_in_one_sampling_is_each_ones_alone():
    """At a grazing angle where crests hide parts of low objects, the visibility of every
    object sampled together equals each object's sampled alone (the batch's split of
    points and heights back to the objects), and somewhere a wave does hide one."""
    low = NADIR.replace("ALTITUDE", "6.0").replace("[0.0, -90.0, 0.0]", "[0.0, -2.0, 0.0]").replace(
        "wind_speed_mps = 3.0", "wind_speed_mps = 12.0")
    objects = "".join(f"[[objects]]\nclass = '{c}'\nnorth_m = {n}\neast_m = {e}\n"
                      for c, n, e in (("boat", 120.0, 0.0), ("pallet", 60.0, -6.0), ("person", 90.0, 9.0),
                                      ("buoy", 45.0, 4.0)))
    scene = _scene(low + objects)
    waves = SceneRenderer(scene).waves
    hidden = 0
    for t in (0.0, 1.7):
        waves.at(t)
        camera = scene.camera_at(t)
        views = object_views(scene, camera, t, waves)
        assert len(views) == 4
        windows = [(v.coverage[0], v.coverage[1], v.coverage[2].shape) for v in views]
        together = waves_visibility(camera, waves, views, windows)
        for view, window, mask in zip(views, windows, together):
            alone = wave_visibility(camera, waves, view, *window)
            np.testing.assert_array_equal(mask, alone)
            np.testing.assert_array_equal(mask, view.visible)
            hidden += int((mask == 0).sum())
    assert hidden > 0
