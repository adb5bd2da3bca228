"""Real aerial photos with full navigation data (shared/data/holmenkollen): the surveyed
light pole, projected through body attitude + camera mount + geodetic position, must land
on the pole in every frame."""

from pathlib import Path

import cv2
import numpy as np
from scipy.ndimage import map_coordinates
from scipy.spatial.transform import Rotation

from seacam.geometry import Camera, Mount
from seacam.geometry.navfile import read_tek5030_camera

POLE_LAT, POLE_LON, POLE_HEIGHT_M = 59.963516, 10.667307, 321.0


def read_frame(txt: Path) -> Camera:
    return read_tek5030_camera(txt, 1404, 936)


def frames(real_data):
    paths = sorted(real_data("holmenkollen").glob("*.txt"))
    assert len(paths) == 22
    return paths


def ridge_score(image, pixels, offset_px):
    """How much the image along a projected vertical segment stands out from 3 px either side."""
    u, v = pixels[:, 0] + offset_px, pixels[:, 1]
    centre = map_coordinates(image, [v, u], order=1)
    left = map_coordinates(image, [v, u - 3], order=1)
    right = map_coordinates(image, [v, u + 3], order=1)
    return float(np.median(np.abs(centre - (left + right) / 2)))


def test_light_pole_lands_inside_every_frame(real_data):
    for txt in frames(real_data):
        camera = read_frame(txt)
        pixel = camera.project_geodetic([POLE_LAT], [POLE_LON], [POLE_HEIGHT_M])
        assert camera.intrinsics.contains(pixel).all(), txt.name


def test_light_pole_projects_onto_the_pole(real_data):
    """The projected segment 5-30 m up the pole runs along a thin vertical line in the
    image: a ridge-score peak within 5 px of the projection, well above the background.
    (Navigation errors leave a few pixels; another pole stands ~20 px away in some frames,
    hence a local peak rather than the global one.)"""
    heights = POLE_HEIGHT_M + np.linspace(5.0, 30.0, 60)
    offsets = np.arange(-12.0, 12.5, 0.5)
    near = np.abs(offsets) <= 5.0
    for txt in frames(real_data):
        camera = read_frame(txt)
        segment = camera.project_geodetic(np.full(60, POLE_LAT), np.full(60, POLE_LON), heights)
        image = cv2.GaussianBlur(cv2.imread(str(txt.with_suffix(".jpg")), cv2.IMREAD_GRAYSCALE).astype(float), (0, 0), 1.0)
        scores = np.array([ridge_score(image, segment, dx) for dx in offsets])
        background = np.median([ridge_score(image, segment, dx) for dx in (-40, -30, 30, 40)])
        peak = np.zeros_like(near)
        peak[1:-1] = (scores[1:-1] >= scores[:-2]) & (scores[1:-1] >= scores[2:])
        candidates = scores[peak & near]
        assert len(candidates) and candidates.max() > 1.5 * background, f"{txt.name}: no pole at the projection"


def test_a_wrong_mount_convention_misses_the_pole(real_data):
    """The test can fail: reading the file's angles as seacam mount angles misses badly."""
    txt = frames(real_data)[0]
    right = read_frame(txt)
    v = [float(x) for x in txt.read_text().split()]
    wrong_mount = Mount.from_angles_deg(*np.degrees(v[11:14][::-1]), v[8:11])
    wrong = Camera.from_body_pose(right.spec, v[14], v[15], v[16], Rotation.from_euler("ZYX", v[17:20][::-1]), wrong_mount)
    good = right.project_geodetic([POLE_LAT], [POLE_LON], [POLE_HEIGHT_M])
    bad = wrong.project_geodetic([POLE_LAT], [POLE_LON], [POLE_HEIGHT_M])
    assert not (np.linalg.norm(good - bad) < 50.0)
