import os
import stat

import pytest

from seacam.cli.options import parse_numbers
from seacam.io import atomic_write_text, check_writable, csv_text, dumps_json
from seacam.errors import BadInputError


def test_atomic_write_gives_ordinary_permissions(tmp_path):
    path = tmp_path / "out.csv"
    atomic_write_text(path, "a\n")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask
    assert not list(tmp_path.glob(".out.csv.*"))


def test_no_overwrite_without_force(tmp_path):
    path = tmp_path / "x.json"
    path.write_text("{}")
    with pytest.raises(BadInputError, match="--force"):
        check_writable(path, force=False)
    assert check_writable(path, force=True) == path


def test_no_nan_in_results():
    assert dumps_json({"a": float("nan"), "b": [1.0, float("inf")]}, indent=None) == '{"a": null, "b": [1.0, null]}'
    assert csv_text(["x", "y"], [[1.5, float("nan")]]) == "x,y\n1.5,\n"


def test_parse_numbers_names_the_option():
    assert parse_numbers("--position", "63.4, 10.4, 65", 3) == (63.4, 10.4, 65.0)
    with pytest.raises(BadInputError, match="--position"):
        parse_numbers("--position", "63.4,10.4", 3)
    with pytest.raises(BadInputError, match="nan"):
        parse_numbers("--position", "63.4,nan,1", 3)
