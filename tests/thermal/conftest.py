"""Synthetic thermal sequences with known objects (fast; the simulator's flights are in
the benchmark): a sea of noisy counts with a slow intensity pattern, warm objects drifting
through, optional flat-field-correction jumps; written as 16-bit PNGs with a pose table."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from seacam.io.poses import POSE_COLUMNS
from seacam.io.tables import csv_text

WIDTH, HEIGHT = 640, 512
# (u, v) at frame 0, (du, dv) per frame, (w, h) px, contrast counts
OBJECTS = [((100, 100), (3, 1), (12, 6), 120), ((400, 300), (-2, 2), (5, 4), 90), ((300, 420), (2, -1), (2, 2), 150)]


def sequence(n: int, seed: int, jump_at: int | None = None, jump_counts: float = 60.0,
             jump_pattern_counts: float = 8.0) -> tuple[list, list]:
    """(frames (H, W) uint16, boxes per frame [(u0, v0, u1, v1)])."""
    rng = np.random.default_rng(seed)
    v, u = np.mgrid[0:HEIGHT, 0:WIDTH]
    pattern = 25.0 * np.exp(-((u - 320) ** 2 + (v - 256) ** 2) / (2 * 250.0 ** 2))  # vignetting
    # an FFC shifts the offset and renews the per-pixel correction: a new fixed pattern
    new_fixed_pattern = rng.normal(0.0, jump_pattern_counts, (HEIGHT, WIDTH))
    frames, boxes = [], []
    for k in range(n):
        image = 8000.0 + pattern + 0.3 * k + rng.normal(0.0, 3.0, (HEIGHT, WIDTH))
        if jump_at is not None and k >= jump_at:
            image += jump_counts + new_fixed_pattern
        frame_boxes = []
        for (u0, v0), (du, dv), (w, h), contrast in OBJECTS:
            a, b = u0 + du * k, v0 + dv * k
            image[b:b + h, a:a + w] += contrast
            frame_boxes.append((a, b, a + w, b + h))
        frames.append(np.clip(image, 0, 65535).astype(np.uint16))
        boxes.append(frame_boxes)
    return frames, boxes


def write_sequence(folder: Path, frames) -> tuple[list[Path], Path]:
    """The frames as 16-bit PNGs and a pose table: Tau2 at nadir, 200 m, flying north."""
    folder.mkdir(parents=True, exist_ok=True)
    paths, rows = [], []
    for k, image in enumerate(frames):
        path = folder / f"f{k:04d}.png"
        cv2.imwrite(str(path), image)
        paths.append(path)
        rows.append([path.name, k / 9.0, 63.44 + k * 1e-5, 10.35, 200.0, 0.0, -90.0, 0.0])
    poses = folder / "poses.csv"
    poses.write_text(csv_text(POSE_COLUMNS, rows))
    return paths, poses


@pytest.fixture
def tiny_dataset():
    """60 chips of two classes (a broad warm slab and a small warm dot), 24 px, with areas."""
    rng = np.random.default_rng(3)
    chips, areas, labels = [], [], []
    for i in range(60):
        chip = rng.normal(100, 3, (24, 24))
        if i % 2:
            chip[8:16, 6:18] += 60
            areas.append(rng.uniform(5, 8))
        else:
            chip[11:13, 11:13] += 60
            areas.append(rng.uniform(0.2, 0.5))
        chips.append(np.clip(chip, 0, 255).astype(np.uint8))
        labels.append(i % 2)
    return np.stack(chips), np.array(areas), np.array(labels), ["slab", "dot"]


@pytest.fixture
def make_sequence():
    """:func:`sequence` as a fixture."""
    return sequence


@pytest.fixture
def write_frames():
    """:func:`write_sequence` as a fixture."""
    return write_sequence
