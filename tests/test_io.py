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


def test_check_writable_refuses_folders_and_paths_below_files(tmp_path):
    from seacam.io.atomic import check_writable, check_writable_folder

    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    with pytest.raises(BadInputError, match="--out: .* is a folder"):
        check_writable(tmp_path, force=True)
    with pytest.raises(BadInputError, match="--plot: cannot make a folder below .*file.txt: it is a file"):
        check_writable(blocker / "deeper" / "x.png", force=False, option="--plot")
    with pytest.raises(BadInputError, match="is a file; give a folder"):
        check_writable_folder(blocker, ["a.csv"], force=True)
    made = check_writable_folder(tmp_path / "new" / "dir", ["a.csv"], force=False)
    assert made.is_dir()


def test_csv_rows_accept_a_byte_order_mark_and_refuse_other_encodings(tmp_path):
    from seacam.io import read_csv_rows

    bom = tmp_path / "bom.csv"
    bom.write_bytes("\ufeffu_px,v_px\n1,2\n".encode("utf-8"))
    assert read_csv_rows(bom, ["u_px", "v_px"]) == [{"u_px": 1.0, "v_px": 2.0}]
    latin = tmp_path / "latin.csv"
    latin.write_bytes("u_px,v_px\n1,2\n\xe9,3\n".encode("latin-1"))
    with pytest.raises(BadInputError, match="latin.csv: not UTF-8 text"):
        read_csv_rows(latin, ["u_px", "v_px"])
    from seacam.cli.options import read_table

    with pytest.raises(BadInputError, match="latin.csv: --pixels: not UTF-8 text"):
        read_table(latin, "--pixels", ["u_px", "v_px"])
