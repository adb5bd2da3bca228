"""Checks at the public boundary: each raises BadInputError naming the field and value."""

from __future__ import annotations

import math

import numpy as np

from seacam.errors import BadInputError

__all__ = ["finite", "positive", "in_range", "points_array"]


def finite(name: str, value: float) -> float:
    """Return ``float(value)`` or raise if it is not a finite number."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise BadInputError(name, f"must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise BadInputError(name, f"must be finite, got {value!r}")
    return number


def positive(name: str, value: float) -> float:
    """Return ``float(value)`` or raise if it is not finite and > 0."""
    number = finite(name, value)
    if number <= 0:
        raise BadInputError(name, f"must be > 0, got {value!r}")
    return number


def in_range(name: str, value: float, low: float, high: float) -> float:
    """Return ``float(value)`` or raise if it is outside the closed range [low, high]."""
    number = finite(name, value)
    if not low <= number <= high:
        raise BadInputError(name, f"must be in [{low:g}, {high:g}], got {value!r}")
    return number


def points_array(name: str, points, width: int) -> np.ndarray:
    """Return ``points`` as a float64 array of shape (N, width); accept a single (width,) row."""
    array = np.asarray(points, dtype=np.float64)
    if array.ndim == 1 and array.shape[0] == width:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != width:
        raise BadInputError(name, f"must have shape (N, {width}), got {array.shape}")
    return array
