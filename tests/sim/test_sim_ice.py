"""Brash ice (a field of small pieces with gaps) and melt ponds on floes."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from seacam.errors import BadInputError
from seacam.sim.frame import LABELS
from seacam.sim.ice import brash_pieces, melt_ponds
from seacam.sim.render import SceneRenderer
from seacam.sim.scene_file import parse_scene
from seacam.sim.sequence import render_sequence
from seacam.sim.truth import read_coco, read_frame_truth

FIELD = np.array([[-8.0, -10.0], [9.0, -8.0], [7.0, 9.0], [-9.0, 7.0]])
NADIR = """
name = "brash"
frames = 1
seed = 5
[camera]
name = "flir-tau2-19mm"
render = "visible"
blur_sigma_px = 0.0
read_noise = 0.0
full_well_e = 0.0
exposure_ms = 0.0
[path]
altitude_m = 60.0
camera_attitude_deg = [0.0, -90.0, 0.0]
[sea]
wind_speed_mps = 3.0
[sun]
elevation_deg = 40.0
azimuth_deg = 30.0
"""


def brash(coverage=0.3, size="[0.4, 1.5]"):
    return (f"[[objects]]\nclass = 'brash'\noutline_m = {FIELD.tolist()}\ncoverage = {coverage}\n"
            f"piece_size_m = {size}\nsize_exponent = 2.0\n")


def test_brash_pieces_cover_the_field_as_asked_without_overlap_with_power_law_sizes():
    field = shapely.Polygon(FIELD)
    pieces = brash_pieces(FIELD * 3.0, 0.3, (0.4, 2.0), 2.0, 0.1, [1, 2])
    polygons = [shapely.Polygon(p.outline_m + [p.north_m, p.east_m]) for p in pieces]
    assert all(shapely.Polygon(FIELD * 3.0).contains(p) for p in polygons)
    union = shapely.union_all(polygons)
    assert union.area == pytest.approx(sum(p.area for p in polygons), rel=1e-9)  # no overlaps: gaps between
    assert union.area / (9.0 * field.area) == pytest.approx(0.3, abs=0.005)
    # n(d) ~ d^-2 on [0.4, 2]: P(d < 0.8) = (1/0.4 - 1/0.8) / (1/0.4 - 1/2) = 0.625; the
    # pieces' circumdiameter is ~0.97 d (their corners at 0.75-1 of the radius)
    diameter = np.array([2.0 * np.hypot(*p.outline_m.T).max() for p in pieces]) / 0.97
    assert (diameter < 0.8).mean() == pytest.approx(0.625, abs=0.04)
    same = brash_pieces(FIELD * 3.0, 0.3, (0.4, 2.0), 2.0, 0.1, [1, 2])
    assert [p.north_m for p in same] == [p.north_m for p in pieces]  # seeded


def test_brash_is_ice_in_the_label_mask_covering_its_fraction_of_the_field():
    for coverage in (0.15, 0.3):
        scene = parse_scene(NADIR + brash(coverage))
        frame = SceneRenderer(scene).render(0)
        ice = frame.labels == LABELS["ice"]
        v, u = np.nonzero(ice)
        area = frame.camera.pixel_footprint_m2(np.column_stack([u, v]).astype(float)).sum()
        # the ice pixels' ground area is the field's covered area (pixels 5 cm across, pieces 0.4-1.5 m)
        assert area / shapely.Polygon(FIELD).area == pytest.approx(coverage, rel=0.06)
        assert {view.obj.cls for view in frame.views} == {"brash"}
        assert len(frame.views) == len(scene.objects)  # every piece in view, each its own object


def test_brash_truth_is_per_piece_in_the_frame_json_and_coco(tmp_path):
    scene = parse_scene(NADIR + brash(0.1))
    render_sequence(scene, tmp_path, 1, progress=False)
    truth = read_frame_truth(tmp_path / "frame_000000.json")
    pieces = [o for o in truth.objects if o.cls == "brash"]
    assert len(pieces) == len(scene.objects)
    coco = read_coco(tmp_path / "coco.json")
    names = {c["id"]: c["name"] for c in coco["categories"]}
    assert sum(names[a["category_id"]] == "brash" for a in coco["annotations"]) == len(pieces)
    assert [names[i] for i in range(1, 6)] == ["boat", "pallet", "person", "buoy", "ice"]  # ids kept


def test_a_brash_field_that_cannot_reach_its_coverage_is_refused():
    with pytest.raises(BadInputError, match=r"objects\[0\]\.coverage"):
        parse_scene(NADIR + brash(0.9))
    with pytest.raises(BadInputError, match=r"objects\[0\]\.piece_size_m"):
        parse_scene(NADIR + brash(0.2, "[2.0, 1.0]"))


def test_melt_ponds_cover_their_fraction_of_the_top_and_darken_the_floe():
    top = np.array([[-10.0, -12.0], [11.0, -9.0], [9.0, 12.0], [-11.0, 8.0]])
    ponds = melt_ponds(top, 0.25)
    union = shapely.union_all([shapely.Polygon(p) for p in ponds])
    assert shapely.Polygon(top).buffer(1e-9).contains(union)
    assert union.area / shapely.Polygon(top).area == pytest.approx(0.25, abs=0.08)
    floe = f"[[objects]]\nclass = 'ice'\noutline_m = {(top * 1.1).tolist()}\n"
    bare = SceneRenderer(parse_scene(NADIR + floe)).render(0)
    ponded = SceneRenderer(parse_scene(NADIR + floe + "melt_pond_fraction = 0.25\n")).render(0)
    ice = bare.labels == LABELS["ice"]
    assert np.array_equal(ice, ponded.labels == LABELS["ice"])  # ponds are part of the floe
    grey_bare = bare.image[ice].astype(float).mean(axis=1)
    grey_ponded = ponded.image[ice].astype(float).mean(axis=1)
    darker = grey_ponded < grey_bare - 20
    # the ponds' share of the floe's pixels: a quarter of the dry top, 0.6 m in from the edge
    floe_polygon = shapely.Polygon(top * 1.1)
    dry = floe_polygon.buffer(-0.6, join_style="mitre").area / floe_polygon.area
    assert darker.mean() == pytest.approx(0.25 * dry, abs=0.06)
    # melt water is bluish: relatively less red than the bare ice
    rgb = ponded.image[ice][darker].astype(float).mean(axis=0)
    assert rgb[2] > 1.1 * rgb[0]


def test_wet_edges_are_darker_than_the_dry_top():
    floe = "[[objects]]\nclass = 'ice'\noutline_m = [[-8, -8], [8, -8], [8, 8], [-8, 8]]\n"
    frame = SceneRenderer(parse_scene(NADIR + floe)).render(0)
    k = frame.camera.intrinsics
    centre = frame.image[int(k.cy) - 5:int(k.cy) + 5, int(k.cx) - 5:int(k.cx) + 5].astype(float).mean()
    ice = frame.labels == LABELS["ice"]
    _, u = np.nonzero(ice)
    rim = ice & (np.abs(np.arange(k.width)[None, :] - u.min()) < 4)  # 4 px = 0.2 m of the 0.6 m rim
    assert frame.image[rim].astype(float).mean() < 0.85 * centre


def test_the_builtin_brash_scene_has_a_field_of_pieces_and_ponded_floes():
    from seacam.sim.scene_file import load_scene

    scene = load_scene("brash-ice")
    pieces = [o for o in scene.objects if o.cls == "brash"]
    floes = [o for o in scene.objects if o.cls == "ice"]
    assert len(pieces) > 500 and len(floes) == 2 and all(f.melt_pond_fraction == 0.2 for f in floes)
