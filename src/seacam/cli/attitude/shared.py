"""What the attitude commands' options share: the ``--plot-dir`` folder of per-frame
pictures, the outputs' checks, and the one line that ends a batch with failed frames
(the batch runner's ``--workers`` and ``--scheduler`` are in ``seacam.cli.options``)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from seacam.errors import BadInputError
from seacam.io.atomic import check_writable, check_writable_folder

__all__ = ["plot_dir_option", "report_failed", "check_outputs"]


def plot_dir_option(what: str):
    """``--plot-dir DIR``: a folder of pictures, one per frame (``--plot`` is one picture)."""
    return typer.Option(None, "--plot-dir", metavar="DIR", file_okay=False,
                        help=f"Folder for one picture per frame: {what}.")


def check_outputs(out: Path, plot_dir: Optional[Path] = None) -> None:
    """A batch's --out can be a file (not a folder, not below a file; an existing one is the
    runner's to resume or, with --force, replace) and --plot-dir a folder."""
    check_writable(out, True)
    if plot_dir is not None:
        check_writable_folder(plot_dir, [], True, "--plot-dir")


def report_failed(failed: list[dict], total: int) -> None:
    """Exit 2 with one line when frames of a batch failed (each was reported as skipped)."""
    if not failed:
        return
    first = failed[0]
    if total == 1:
        raise BadInputError("IMAGES", first["error"])
    raise BadInputError("IMAGES", f"{len(failed)} of {total} images failed; first: {first['error']}")
