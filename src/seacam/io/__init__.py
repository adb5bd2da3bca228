"""The lowest floor above errors and validation: files in and out (atomic writes, JSON
without NaN, CSV tables, images) and where the real data lives."""

from seacam.io.atomic import atomic_write_bytes, atomic_write_text, check_writable
from seacam.io.data import DATA_ENV, data_dir
from seacam.io.images import read_image
from seacam.io.jsonfile import dumps_json, to_jsonable
from seacam.io.tables import csv_text, read_csv_rows

__all__ = ["atomic_write_bytes", "atomic_write_text", "check_writable", "DATA_ENV", "data_dir", "read_image",
           "dumps_json", "to_jsonable", "csv_text", "read_csv_rows"]
