"""Thermal frames as the sensor gave them (16-bit counts, or 8 bit) and the dataset-wide
16 -> 8 bit normalisation of thesis 6.2: the smallest and largest count of the whole
dataset map to 0 and 255, found in one streaming pass (one frame in memory at a time)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import cv2
import numpy as np

from seacam.errors import BadInputError
from seacam.io.frames import Frame

__all__ = ["Normalisation", "load_thermal", "normalisation_of", "to_8bit"]


@dataclass(frozen=True)
class Normalisation:
    """Counts ``low`` -> 0 and ``high`` -> 255 (thesis 6.2); ``bits`` of the source."""

    low: float
    high: float
    bits: int = 16

    def __post_init__(self):
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.high > self.low):
            raise BadInputError("normalisation", f"needs high > low, got [{self.low}, {self.high}]")


def load_thermal(frame: Frame) -> np.ndarray:
    """A frame as a 2-D array of counts (uint16 or uint8); colour frames (a video, an
    8-bit JPEG) become grey by their mean channel. BadInputError naming the frame if it
    cannot be read or is not an image."""
    try:
        image = frame.load()
    except BadInputError as error:
        raise BadInputError("FRAMES", error.problem, frame.name) from None
    if image is None or image.ndim not in (2, 3) or image.size == 0:
        raise BadInputError("FRAMES", "not a single-channel or colour image", frame.name)
    if image.ndim == 3:
        image = image[..., :3].mean(axis=2).round().astype(image.dtype)
    if image.dtype not in (np.uint8, np.uint16):
        raise BadInputError("FRAMES", f"pixels must be 8 or 16 bit unsigned, got {image.dtype}", frame.name)
    return image


def normalisation_of(images: Iterable[np.ndarray], clip_fraction: float = 1e-4) -> Normalisation:
    """The dataset-wide range of ``images`` (an iterable, consumed once: one frame in
    memory at a time, the counts gathered in a 65,536-bin histogram).

    ``clip_fraction`` of all pixels may fall below ``low`` and as many above ``high``:
    0 is the thesis's smallest and largest count (6.2); the default 1e-4 keeps one hot
    boat from squeezing the whole sea into a dozen grey levels.
    """
    if not 0.0 <= clip_fraction < 0.5:
        raise BadInputError("--clip-fraction", f"must be in [0, 0.5), got {clip_fraction!r}")
    histogram = np.zeros(1 << 16, np.int64)
    bits = 8
    for image in images:
        histogram += np.bincount(image.ravel(), minlength=1 << 16)[: 1 << 16]
        bits = max(bits, 16 if image.dtype == np.uint16 else 8)
    total = histogram.sum()
    if total == 0:
        raise BadInputError("FRAMES", "no frames to normalise")
    cumulative = np.cumsum(histogram)
    low = int(np.searchsorted(cumulative, clip_fraction * total, side="right"))
    high = int(np.searchsorted(cumulative, (1.0 - clip_fraction) * total, side="left"))
    if clip_fraction == 0.0:
        low, high = int(np.flatnonzero(histogram)[0]), int(np.flatnonzero(histogram)[-1])
    return Normalisation(float(low), float(max(high, low + 1)), bits)


def to_8bit(image: np.ndarray, norm: Normalisation) -> np.ndarray:
    """Counts -> 8 bit by the dataset-wide mapping, rounded and clipped (a later frame may
    exceed it): (H, W) uint8 or uint16 -> (H, W) uint8."""
    scale = 255.0 / (norm.high - norm.low)
    # OpenCV's saturating convert: round(scale * count - scale * low) clipped to 0..255 in
    # one pass, a third of numpy's float, round, clip and cast (a count exactly half way
    # between two levels may round the other way)
    return cv2.addWeighted(image, scale, image, 0.0, -norm.low * scale, dtype=cv2.CV_8U)
