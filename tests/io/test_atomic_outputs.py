"""Outputs are written whole, with the usual permissions, and never overwritten without
force: the one atomic writer (seacam.io.atomic) and search's writers built on it."""

from __future__ import annotations

import os
import stat

import pytest

from seacam.errors import BadInputError
from seacam.io.atomic import atomic_write_text, check_writable
from seacam.search.export import write_text


def usual_mode():
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def test_search_outputs_are_readable_by_others_and_refuse_overwrite(tmp_path):
    path = tmp_path / "plan.geojson"
    write_text(path, "{}\n")
    assert stat.S_IMODE(path.stat().st_mode) == usual_mode()   # not mkstemp's owner-only 0600
    with pytest.raises(BadInputError) as refused:
        write_text(path, "[]\n")
    assert refused.value.field == "--out" and "--force" in str(refused.value)
    assert path.read_text() == "{}\n"
    write_text(path, "[]\n", force=True)
    assert path.read_text() == "[]\n"
    assert [p.name for p in tmp_path.iterdir()] == ["plan.geojson"]   # no temporary left


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "table.csv"
    atomic_write_text(path, "old\n")

    def no_rename(source, target):
        raise OSError("disk full")

    monkeypatch.setattr("seacam.io.atomic.os.replace", no_rename)
    with pytest.raises(OSError):
        atomic_write_text(path, "new\n")
    assert path.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["table.csv"]
    with pytest.raises(BadInputError):
        check_writable(path, force=False)
