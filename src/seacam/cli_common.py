"""Pieces every command shares: parsing number lists, atomic output, JSON without NaN."""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from seacam.errors import BadInputError

__all__ = [
    "parse_numbers",
    "check_writable",
    "atomic_write_text",
    "atomic_write_bytes",
    "to_jsonable",
    "dumps_json",
    "read_csv_rows",
    "csv_text",
    "DSM_SURFACE_HELP",
    "dsm_surface_choice",
]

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


def check_writable(path: Path, force: bool, option: str = "--out") -> Path:
    """Refuse to overwrite an existing output unless ``force``."""
    path = Path(path)
    if path.exists() and not force:
        raise BadInputError(option, f"{path} exists (use --force to overwrite)")
    if path.parent and not path.parent.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
    return path


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to a temporary file beside ``path``, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        # mkstemp makes the file private (0600); a result file gets the usual permissions
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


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
    return json.dumps(to_jsonable(value), indent=indent, allow_nan=False)


def csv_text(header: list[str], rows: Iterable[Iterable[Any]]) -> str:
    """CSV text; non-finite floats are written as empty fields, never 'nan'."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        cells = []
        for cell in row:
            if isinstance(cell, (float, np.floating)):
                cells.append(repr(float(cell)) if math.isfinite(cell) else "")
            else:
                cells.append(cell)
        writer.writerow(cells)
    return buffer.getvalue()


def read_csv_rows(path: Path, required: list[str], text: tuple[str, ...] = ()) -> list[dict]:
    """Rows of a CSV with the ``required`` numeric columns (floats) and ``text`` columns
    (strings); errors name the file, line and column."""
    path = Path(path)
    if not path.is_file():
        raise BadInputError(str(path), "file not found")
    with path.open(newline="") as stream:
        reader = csv.DictReader(stream)
        header = [h.strip() for h in (reader.fieldnames or [])]
        missing = [c for c in (*text, *required) if c not in header]
        if missing:
            raise BadInputError(missing[0], "missing column", str(path))
        rows = []
        for line, raw in enumerate(reader, start=2):
            record = {k.strip(): (v or "").strip() for k, v in raw.items() if k is not None}
            row = {column: record[column] for column in text}
            for column in required:
                try:
                    value = float(record[column])
                except ValueError:
                    raise BadInputError(column, f"{record[column]!r} is not a number", f"{path}:{line}") from None
                if not math.isfinite(value):
                    raise BadInputError(column, f"must be finite, got {record[column]!r}", f"{path}:{line}")
                row[column] = value
            rows.append(row)
    return rows
