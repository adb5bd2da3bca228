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


def read_csv_rows(path: Path, required: list[str], text: tuple[str, ...] = (),
                  option: str | None = None) -> list[dict]:
    """Rows of a CSV with the ``required`` numeric columns (floats) and ``text`` columns
    (strings); errors name the file, line and column (and ``option``, the flag that gave
    the file, where a whole-file problem is reported).

    The file must be UTF-8; a byte-order mark (as spreadsheets write it) is accepted.
    """
    path = Path(path)
    field = option or str(path)
    if not path.is_file():
        raise BadInputError(field, f"file not found: {path}" if option else "file not found")
    try:
        with path.open(newline="", encoding="utf-8-sig") as stream:
            return _rows(csv.DictReader(stream), path, required, text)
    except UnicodeDecodeError as error:
        raise BadInputError(field, f"not UTF-8 text (byte {error.start})", str(path)) from None
    except csv.Error as error:
        raise BadInputError(field, f"not a readable CSV table ({error})", str(path)) from None


def _rows(reader: csv.DictReader, path: Path, required: list[str], text: tuple[str, ...]) -> list[dict]:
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
