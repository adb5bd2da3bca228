"""What the attitude commands' options share: the batch runner's
``--workers``, ``--scheduler`` and ``--force``."""

from __future__ import annotations

import contextlib
from typing import Iterator

import typer

from seacam.io.batch import BatchInterrupted, BatchOptions, check_batch_options

__all__ = ["batch_options", "interruption_reported", "WORKERS_HELP", "SCHEDULER_HELP"]

WORKERS_HELP = ("Run the images on a local Dask cluster of this many single-thread worker processes "
                "(default: one after the other in this process); the rows are the same.")
SCHEDULER_HELP = ("Run the images on an existing Dask cluster at this address (tcp://host:8786); its "
                  "workers must have seacam and see the input files.")


def batch_options(workers: int | None, scheduler: str | None, force: bool, label: str,
                  progress: bool = True) -> BatchOptions:
    """The batch runner's options from ``--workers``, ``--scheduler``, ``--force``, checked."""
    options = BatchOptions(workers=workers, scheduler=scheduler, force=force, progress=progress, label=label)
    check_batch_options(options)
    return options


@contextlib.contextmanager
def interruption_reported() -> Iterator[None]:
    """Ctrl-C in a batch: one line saying how far it got (its tables and manifest are
    kept), then exit code 130."""
    try:
        yield
    except BatchInterrupted as stop:
        typer.echo(f"seacam: {stop}", err=True)
        raise typer.Exit(130) from None
