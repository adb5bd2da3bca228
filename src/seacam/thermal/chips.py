"""Chips: each object's window cut from its frame, sized from the geometry rather than the
class (the fix of thesis 6.5), and the dataset folder that holds them.

A chip covers a fixed ground size, the largest expected object plus a margin on each
side: ``chip_side_px = ceil((largest_object_m + 2 margin_m) / pixel_m)`` with ``pixel_m``
the ground size of the object's centre pixel (from altitude and attitude), then resampled
to ``input_px`` square. So the network sees every object at one scale, whatever the
altitude, and nothing about the chip's size gives the class away.

Dataset folder (docs/thermal.md)::

    dataset.json      classes, input_px, largest_object_m, margin_m, normalisation, source
    chips8/NAME.png   8-bit chips (dataset-wide normalisation, thesis 6.2)
    chips16/NAME.png  16-bit chips (raw counts), where the source had 16 bit
    labels.csv        chip, label, auto_label, area_m2, frame, u_px, v_px, lat_deg,
                      lon_deg, distance_m, angle_deg
    corrections.csv   optional, edited by a person: chip, label (overrides labels.csv)
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np

from seacam.errors import BadInputError
from seacam.io.atomic import atomic_write_bytes, atomic_write_text
from seacam.io.jsonfile import dumps_json
from seacam.io.tables import csv_text, read_csv_rows

__all__ = ["ChipConfig", "LabelRule", "auto_label", "chip_side_px", "resolving_input_px", "cut_chip", "Dataset", "write_dataset",
           "read_dataset", "LABEL_COLUMNS", "FORMAT"]

FORMAT = "seacam-thermal-chips/1"
LABEL_COLUMNS = ["chip", "label", "auto_label", "area_m2", "frame", "u_px", "v_px", "lat_deg", "lon_deg",
                 "distance_m", "angle_deg"]


@dataclass(frozen=True)
class ChipConfig:
    """``largest_object_m``: the largest object expected (a 26 ft boat is 7.9 m);
    ``margin_m`` added on each side; ``input_px`` the side the chip is resampled to."""

    largest_object_m: float = 9.0
    margin_m: float = 1.0
    input_px: int = 32

    def __post_init__(self):
        if not (self.largest_object_m > 0 and self.margin_m >= 0):
            raise BadInputError("--largest-object-m", "must be > 0 (and the margin >= 0)")
        if not 8 <= self.input_px <= 256:
            raise BadInputError("--input-px", f"must be in [8, 256], got {self.input_px}")


@dataclass(frozen=True)
class LabelRule:
    """Automatic labels from the observed area (thesis 6.2.2): at least ``boat_m2`` is a
    boat, at least ``pallet_m2`` a pallet, smaller a person or buoy."""

    boat_m2: float = 4.0
    pallet_m2: float = 0.75


def auto_label(area_m2: float, rule: LabelRule = LabelRule()) -> str:
    """'boat', 'pallet' or 'person-or-buoy' from the observed area (6.2.2)."""
    if area_m2 >= rule.boat_m2:
        return "boat"
    return "pallet" if area_m2 >= rule.pallet_m2 else "person-or-buoy"


def chip_side_px(pixel_m: float, config: ChipConfig) -> int:
    """Side in frame pixels of the window covering the largest object and its margins."""
    return max(3, int(math.ceil((config.largest_object_m + 2.0 * config.margin_m) / pixel_m)))


def resolving_input_px(config: ChipConfig, pixel_m: float) -> int:
    """The ``input_px`` at which a chip's pixel is no larger than a camera ground pixel of
    ``pixel_m`` metres: ``ceil((largest_object_m + 2 margin_m) / pixel_m)``. An object seen
    through pixels of that size (or coarser) keeps every one of them in its chip; finer
    ones are averaged down (INTER_AREA)."""
    if not pixel_m > 0:
        raise BadInputError("pixel_m", f"must be > 0, got {pixel_m}")
    return int(math.ceil((config.largest_object_m + 2.0 * config.margin_m) / pixel_m - 1e-9))


def cut_chip(image: np.ndarray, centre_px, side_px: int, input_px: int) -> np.ndarray:
    """The ``side_px`` window centred on ``centre_px`` (u, v), edges replicated where it
    leaves the frame, resampled to (input_px, input_px) in the image's own dtype."""
    u, v = int(round(centre_px[0])), int(round(centre_px[1]))
    height, width = image.shape[:2]
    u0, v0 = u - side_px // 2, v - side_px // 2
    # the window's rows and columns, clamped into the frame: the edges replicated
    rows = np.clip(np.arange(v0, v0 + side_px), 0, height - 1)
    cols = np.clip(np.arange(u0, u0 + side_px), 0, width - 1)
    if rows[0] == v0 and rows[-1] == v0 + side_px - 1 and cols[0] == u0 and cols[-1] == u0 + side_px - 1:
        window = image[v0:v0 + side_px, u0:u0 + side_px]
    else:
        window = image[np.ix_(rows, cols)]
    interpolation = cv2.INTER_AREA if side_px >= input_px else cv2.INTER_LINEAR
    return cv2.resize(window, (input_px, input_px), interpolation=interpolation)


@dataclass
class Dataset:
    """Chips in memory: ``chips8`` (N, S, S) uint8, ``chips16`` (N, S, S) uint16 or None,
    ``labels`` (N,) int indices into ``classes``, ``areas_m2`` (N,), ``names`` (N,),
    ``groups`` (N,) the frame each chip came from (folds keep a frame's chips together),
    ``meta`` the dataset.json record."""

    chips8: np.ndarray
    chips16: np.ndarray | None
    labels: np.ndarray
    areas_m2: np.ndarray
    classes: list[str]
    names: list[str]
    groups: list[str]
    meta: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.labels)

    def chips(self, bits: int) -> np.ndarray:
        """The chips of one bit depth; BadInputError (``--bits``) where there are none."""
        if bits == 16:
            if self.chips16 is None:
                raise BadInputError("--bits", "this dataset has no 16-bit chips (its source was 8 bit)")
            return self.chips16
        return self.chips8


def _png(image: np.ndarray) -> bytes:
    ok, data = cv2.imencode(".png", image)
    if not ok:
        raise BadInputError("chip", "cannot be encoded as PNG")
    return data.tobytes()


def write_dataset(folder: Path, rows: list[dict], chips8: list, chips16: list | None, meta: dict) -> None:
    """Write a dataset folder: ``rows`` (dicts with :data:`LABEL_COLUMNS`), one chip of
    each bit depth per row, and ``meta`` (classes, chip settings, source) as dataset.json."""
    folder = Path(folder)
    for row, chip in zip(rows, chips8):
        atomic_write_bytes(folder / "chips8" / f"{row['chip']}.png", _png(chip))
    if chips16 is not None:
        for row, chip in zip(rows, chips16):
            atomic_write_bytes(folder / "chips16" / f"{row['chip']}.png", _png(chip))
    atomic_write_text(folder / "labels.csv", csv_text(LABEL_COLUMNS, ([r.get(c) for c in LABEL_COLUMNS] for r in rows)))
    atomic_write_text(folder / "dataset.json", dumps_json({"format": FORMAT, **meta, "count": len(rows),
                                                           "bits": [8, 16] if chips16 is not None else [8]}))


def read_dataset(folder: Path) -> Dataset:
    """Read a dataset folder, with its corrections.csv applied; errors name the file."""
    folder = Path(folder)
    meta_path = folder / "dataset.json"
    if not meta_path.is_file():
        raise BadInputError("DATASET", "not a dataset folder (no dataset.json)", str(folder))
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, ValueError) as error:
        raise BadInputError("dataset.json", f"not readable JSON ({error})", str(meta_path)) from None
    rows = read_csv_rows(folder / "labels.csv", ["area_m2"], text=("chip", "label"), optional=("frame",))
    if not rows:
        raise BadInputError("labels.csv", "has no rows", str(folder / "labels.csv"))
    labels = {r["chip"]: r["label"] for r in rows}
    corrections = folder / "corrections.csv"
    if corrections.is_file():
        for line, fix in enumerate(read_csv_rows(corrections, [], text=("chip", "label")), start=2):
            if fix["chip"] not in labels:
                raise BadInputError("chip", f"{fix['chip']!r} is not in labels.csv", f"{corrections}:{line}")
            labels[fix["chip"]] = fix["label"]
    classes = list(meta.get("classes") or sorted(set(labels.values())))
    chips8, chips16 = [], []
    has16 = 16 in meta.get("bits", [8])
    for line, row in enumerate(rows, start=2):
        name = row["chip"]
        if labels[name] not in classes:
            raise BadInputError("label", f"{labels[name]!r} is not one of the classes {classes}",
                                f"{folder / 'labels.csv'}:{line}")
        if not row["area_m2"] > 0:
            raise BadInputError("area_m2", f"must be > 0, got {row['area_m2']}", f"{folder / 'labels.csv'}:{line}")
        for bits, store in ((8, chips8), (16, chips16)) if has16 else ((8, chips8),):
            path = folder / f"chips{bits}" / f"{name}.png"
            chip = cv2.imread(str(path), cv2.IMREAD_UNCHANGED) if path.is_file() else None
            if chip is None:
                raise BadInputError("chip", f"labels.csv names {name!r}, which is not a readable chip in "
                                    f"chips{bits}/", f"{folder / 'labels.csv'}:{line}")
            store.append(chip)
    shapes = {c.shape for c in chips8}
    if len(shapes) != 1:
        raise BadInputError("chips8", f"chips differ in size: {sorted(shapes)}", str(folder))
    return Dataset(np.stack(chips8), np.stack(chips16) if has16 else None,
                   np.array([classes.index(labels[r["chip"]]) for r in rows]),
                   np.array([r["area_m2"] for r in rows], float), classes, [r["chip"] for r in rows],
                   [r["frame"] for r in rows], meta)


def chip_meta(config: ChipConfig, classes: list[str], source: str, normalisation=None) -> dict:
    """The dataset.json record of chips cut with ``config``."""
    return {"classes": classes, **asdict(config), "source": source,
            "normalisation": None if normalisation is None else asdict(normalisation)}
