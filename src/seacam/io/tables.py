"""CSV tables: written without 'nan' cells, read with errors naming file, line and column."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from seacam.errors import BadInputError

__all__ = ["csv_text", "read_csv_rows", "cell_number"]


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


def read_csv_rows(path: Path, required: list[str], text: tuple[str, ...] = (),
                  optional: tuple[str, ...] = ()) -> list[dict]:
    """Rows of a CSV with the ``required`` numeric columns (floats), ``text`` columns
    (strings) and ``optional`` text columns ("" where the file lacks them); errors name the
    file, line and column. UTF-8, with or without the byte-order mark spreadsheets write."""
    path = Path(path)
    if not path.is_file():
        raise BadInputError(str(path), "file not found")
    try:
        content = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as error:
        raise BadInputError(str(path), f"not UTF-8 text (byte {error.start})") from None
    with io.StringIO(content, newline="") as stream:
        reader = csv.DictReader(stream)
        header = [h.strip() for h in (reader.fieldnames or [])]
        missing = [c for c in (*text, *required) if c not in header]
        if missing:
            raise BadInputError(missing[0], "missing column", str(path))
        rows = []
        for line, raw in enumerate(reader, start=2):
            record = {k.strip(): (v or "").strip() for k, v in raw.items() if k is not None}
            row = {column: record[column] for column in text}
            row.update({column: record.get(column, "") for column in optional})
            for column in required:
                row[column] = cell_number(column, record[column], f"{path}:{line}")
            rows.append(row)
    return rows


def cell_number(column: str, text: str, where: str) -> float:
    """A CSV cell as a finite float; BadInputError naming the column and ``where`` if not."""
    try:
        value = float(text)
    except ValueError:
        raise BadInputError(column, f"{text!r} is not a number", where) from None
    if not math.isfinite(value):
        raise BadInputError(column, f"must be finite, got {text!r}", where)
    return value
