"""Outputs written whole or not at all: a temporary file beside the target, renamed into
place, with the usual permissions; nothing overwritten without ``force``."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from seacam.errors import BadInputError

__all__ = ["check_writable", "check_writable_folder", "atomic_write_bytes", "atomic_write_text"]


def check_writable(path: Path, force: bool, option: str = "--out") -> Path:
    """``path`` if an output can be written there: new, or existing and ``force``; never a
    folder, never below a file. Creates the missing folders above it. Every refusal is a
    BadInputError naming ``option``."""
    path = Path(path)
    if path.is_dir():
        raise BadInputError(option, f"{path} is a folder; give a file name")
    if path.exists() and not force:
        raise BadInputError(option, f"{path} exists (use --force to overwrite)")
    _make_folder(path.parent, option)
    return path


def check_writable_folder(path: Path, names, force: bool, option: str = "--out") -> Path:
    """The folder ``path`` (created if missing) if each of ``names`` can be written in it."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise BadInputError(option, f"{path} is a file; give a folder")
    for name in names:
        check_writable(path / name, force, option)
    _make_folder(path, option)
    return path


def _make_folder(folder: Path, option: str) -> None:
    for above in (folder, *folder.parents):
        if above.exists():
            if not above.is_dir():
                raise BadInputError(option, f"cannot make a folder below {above}: it is a file")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise BadInputError(option, f"cannot make the folder {folder}: {error.strerror}") from None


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
    """:func:`atomic_write_bytes` of ``text`` in UTF-8."""
    atomic_write_bytes(path, text.encode("utf-8"))
