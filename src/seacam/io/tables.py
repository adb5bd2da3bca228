"""CSV tables: written without 'nan' cells, read with errors naming file, line and column."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from seacam.errors import BadInputError

__all__ = ["csv_text", "read_csv_rows"]


def csv_cells(row: Iterable[Any]) -> list[str]:
    """The cells of one row as :func:`csv_text` writes them: floats as ``repr`` (they read
    back exactly), non-finite floats and None as empty fields, never 'nan'."""
    cells = []
    for cell in row:
        if cell is None:
            cells.append("")
        elif isinstance(cell, (float, np.floating)):
            cells.append(repr(float(cell)) if math.isfinite(cell) else "")
        else:
            cells.append(str(cell))
    return cells


def csv_text(header: list[str], rows: Iterable[Iterable[Any]]) -> str:
    """CSV text; non-finite floats are written as empty fields, never 'nan'."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow(csv_cells(row))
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
