"""A skyline given by the user as a CSV of (column, row[, confidence]) pixels."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from seacam.attitude.skyline.types import DetectedSkyline
from seacam.errors import BadInputError
from seacam.io.tables import cell_number

__all__ = ["read_skyline_csv"]


def read_skyline_csv(path: str | Path, image_size: tuple[int, int] | None = None) -> DetectedSkyline:
    """A skyline given as a CSV of (column, row[, confidence]) pixels.

    A header line is optional (``column,row[,confidence]``); extra columns such as the
    ``file`` of ``seacam attitude horizon`` output are accepted when the header names them
    (then only one file may be present).

    Parameters
    ----------
    path : the CSV file
    image_size : (width, height), optional; columns outside [0, width) or rows outside
        [0, height) are errors.

    Raises
    ------
    BadInputError
        Naming the file and line: non-numeric or non-finite values, a column outside the
        image, fewer than 2 points, repeated columns, or more than one file.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise BadInputError("skyline", f"cannot read: {error.strerror or error}", str(path)) from None
    reader = list(csv.reader(text.splitlines()))
    header = None
    names = ("column", "row", "confidence")
    data_start = 0
    for number, record in enumerate(reader):
        if not record or not "".join(record).strip() or record[0].lstrip().startswith("#"):
            continue
        fields = [value.strip().lower() for value in record]
        if "column" in fields and "row" in fields:
            header = fields
            data_start = number + 1
        else:
            data_start = number
        break
    columns, rows, confidence, files = [], [], [], set()
    for number in range(data_start, len(reader)):
        record = reader[number]
        line = f"{path}:{number + 1}"
        if not record or not "".join(record).strip() or record[0].lstrip().startswith("#"):
            continue
        if header is not None:
            if len(record) != len(header):
                raise BadInputError("skyline", f"expected {len(header)} fields, got {len(record)}", line)
            values = dict(zip(header, (value.strip() for value in record)))
            if "file" in values:
                files.add(values["file"])
            fields = [values[name] for name in names if name in values]
        else:
            fields = [value.strip() for value in record]
            if len(fields) not in (2, 3):
                raise BadInputError("skyline", f"expected column,row[,confidence], got {len(fields)} fields", line)
        parsed = [cell_number(name, value, line) for name, value in zip(names, fields)]
        column, row = parsed[0], parsed[1]
        if image_size is not None:
            width, height = image_size
            if not 0 <= column <= width - 1:
                raise BadInputError("column", f"outside the image (0..{width - 1}), got {column:g}", line)
            if not 0 <= row <= height - 1:
                raise BadInputError("row", f"outside the image (0..{height - 1}), got {row:g}", line)
        if len(parsed) == 3 and not 0 <= parsed[2] <= 1:
            raise BadInputError("confidence", f"must be in [0, 1], got {parsed[2]:g}", line)
        columns.append(column)
        rows.append(row)
        confidence.append(parsed[2] if len(parsed) == 3 else 1.0)
    if len(files) > 1:
        raise BadInputError("skyline", f"holds {len(files)} files; give one file's rows", str(path))
    if len(columns) < 2:
        raise BadInputError("skyline", f"needs at least 2 points, got {len(columns)}", str(path))
    columns_array = np.asarray(columns)
    order = np.argsort(columns_array, kind="stable")
    columns_array = columns_array[order]
    if np.any(np.diff(columns_array) == 0):
        repeated = columns_array[np.flatnonzero(np.diff(columns_array) == 0)[0]]
        raise BadInputError("column", f"repeated column {repeated:g}", str(path))
    return DetectedSkyline(columns_array, np.asarray(rows)[order], np.asarray(confidence)[order], "csv")
