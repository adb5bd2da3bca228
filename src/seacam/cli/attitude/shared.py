"""What the attitude commands' options share: the batch runner's ``--workers``,
``--scheduler`` and ``--force``, the ``--plot-dir`` folder of per-frame pictures, and the
one line that ends a batch with failed frames."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Iterator, Optional

import typer

from seacam.cli import options as opt
from seacam.errors import BadInputError
from seacam.io.atomic import check_writable, check_writable_folder
from seacam.io.batch import BatchInterrupted, BatchOptions, check_batch_options

__all__ = ["batch_options", "interruption_reported", "workers_option", "scheduler_option", "plot_dir_option",
           "report_failed", "check_outputs", "MAX_WORKERS"]

MAX_WORKERS = 1024


def workers_option():
    """``--workers N``: a local Dask cluster of N single-thread processes."""
    return opt.number_option(None, "--workers", "Run the frames on a local Dask cluster of this many single-thread "
                             "worker processes (default: one after the other in this process); the rows are the same.",
                             1, MAX_WORKERS)


def scheduler_option():
    """``--scheduler ADDRESS`` of an existing Dask cluster."""
    return typer.Option(None, "--scheduler", metavar="ADDRESS",
                        help="Run the frames on an existing Dask cluster at this address (tcp://host:8786); its "
                             "workers must have seacam and see the input files.")


def plot_dir_option(what: str):
    """``--plot-dir DIR``: a folder of pictures, one per frame (``--plot`` is one picture)."""
    return typer.Option(None, "--plot-dir", metavar="DIR", file_okay=False,
                        help=f"Folder for one picture per frame: {what}.")


def batch_options(workers: int | None, scheduler: str | None, force: bool, label: str,
                  progress: bool = True) -> BatchOptions:
    """The batch runner's options from ``--workers``, ``--scheduler``, ``--force``, checked."""
    options = BatchOptions(workers=workers, scheduler=scheduler, force=force, progress=progress, label=label)
    check_batch_options(options)
    return options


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


@contextlib.contextmanager
def interruption_reported() -> Iterator[None]:
    """Ctrl-C in a batch: one line saying how far it got (its tables and manifest are
    kept), then exit code 130."""
    try:
        yield
    except BatchInterrupted as stop:
        typer.echo(f"seacam: {stop}", err=True)
        raise typer.Exit(130) from None
