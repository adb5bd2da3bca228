"""JSON as seacam writes it: numpy values made plain, NaN and inf as null, never 'NaN'."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["to_jsonable", "dumps_json"]


def to_jsonable(value: Any) -> Any:
    """numpy scalars/arrays -> Python; NaN and inf -> None (JSON has no NaN)."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, Path):
        return str(value)
    return value


def dumps_json(value: Any, indent: int | None = 2) -> str:
    """JSON text of ``value`` after :func:`to_jsonable` (refuses NaN rather than writing it)."""
    return json.dumps(to_jsonable(value), indent=indent, allow_nan=False)
