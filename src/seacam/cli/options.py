"""What every command's options share: number lists, the DSM surface choice."""

from __future__ import annotations

import math

from seacam.errors import BadInputError

__all__ = ["parse_numbers", "DSM_SURFACE_HELP", "dsm_surface_choice"]

DSM_SURFACE_HELP = ("What the DSM's values are: auto (the file's AREA_OR_POINT tag; .hgt tiles: point), "
                    "area (cell means) or point (heights at cell centres), both drawn as a cubic spline, "
                    "or bilinear (drawn as stored, the thesis's way).")


def dsm_surface_choice(value: str) -> str:
    """The ``--dsm-surface`` value, checked (auto, area, point or bilinear)."""
    choices = ("auto", "area", "point", "bilinear")
    if value not in choices:
        raise BadInputError("--dsm-surface", f"must be one of {', '.join(choices)}, got {value!r}")
    return value


def parse_numbers(option: str, text: str, count: int) -> tuple[float, ...]:
    """'1.5,2,3' -> (1.5, 2.0, 3.0); exactly ``count`` finite numbers or BadInputError."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != count:
        raise BadInputError(option, f"needs {count} comma-separated numbers, got {text!r}")
    values = []
    for part in parts:
        try:
            value = float(part)
        except ValueError:
            raise BadInputError(option, f"{part!r} is not a number (in {text!r})") from None
        if not math.isfinite(value):
            raise BadInputError(option, f"must be finite, got {text!r}")
        values.append(value)
    return tuple(values)
