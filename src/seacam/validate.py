"""Checks at the public boundary: each raises BadInputError naming the field and value."""

from __future__ import annotations

import math

import numpy as np

from seacam.errors import BadInputError

__all__ = ["finite", "positive", "in_range", "interval_text", "points_array"]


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


def in_range(name: str, value: float, low: float | None, high: float | None, *,
             open_low: bool = False) -> float:
    """Return ``float(value)`` (an int stays an int, compared exactly) or raise if it is
    outside [low, high] (``(low, high]`` with ``open_low``; None: no bound that side)."""
    number = value if isinstance(value, int) and not isinstance(value, bool) else finite(name, value)
    above = low is None or (number > low if open_low else number >= low)
    below = high is None or number <= high
    if not (above and below):
        raise BadInputError(name, f"must be in {interval_text(low, high, open_low)}, got {value!r}")
    return number


def interval_text(low: float | None, high: float | None, open_low: bool = False) -> str:
    """``[low, high]`` (``(low, high]`` with ``open_low``; a missing bound is -inf or inf)."""
    return f"{'(' if open_low else '['}{'-inf' if low is None else f'{low:g}'}, {'inf' if high is None else f'{high:g}'}]"


def points_array(name: str, points, width: int) -> np.ndarray:
    """Return ``points`` as a float64 array of shape (N, width); accept a single (width,) row."""
    array = np.asarray(points, dtype=np.float64)
    if array.ndim == 1 and array.shape[0] == width:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != width:
        raise BadInputError(name, f"must have shape (N, {width}), got {array.shape}")
    return array
