"""Where the real data measured by others lives: ``$SEACAM_DATA``, else ``../shared/data``
beside the checkout (the folder the project's README describes)."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["data_dir", "DATA_ENV"]

DATA_ENV = "SEACAM_DATA"
# src/seacam/io/data.py -> the checkout is parents[3]; shared/ stands beside it
_BESIDE_CHECKOUT = Path(__file__).resolve().parents[4] / "shared" / "data"


def data_dir() -> Path:
    """The real-data folder (it may not exist: callers say what they need from it)."""
    value = os.environ.get(DATA_ENV)
    return Path(value).expanduser() if value else _BESIDE_CHECKOUT
