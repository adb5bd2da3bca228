"""What the attitude commands' options share: ``--position`` and the batch runner's
``--workers``, ``--scheduler`` and ``--force``."""

from __future__ import annotations

import contextlib
from typing import Iterator

import typer

from seacam.cli.options import parse_numbers
from seacam.io.batch import BatchInterrupted, BatchOptions, check_batch_options
from seacam.validate import in_range, positive

__all__ = ["parse_position", "batch_options", "interruption_reported", "WORKERS_HELP", "SCHEDULER_HELP"]

WORKERS_HELP = ("Run the images on a local Dask cluster of this many single-thread worker processes "
                "(default: one after the other in this process); the rows are the same.")
SCHEDULER_HELP = ("Run the images on an existing Dask cluster at this address (tcp://host:8786); its "
                  "workers must have seacam and see the input files.")


def parse_position(text: str) -> tuple[float, float, float]:
    """``--position LAT,LON,ALT``: degrees, degrees, metres above mean sea level."""
    lat, lon, alt = parse_numbers("--position", text, 3)
    in_range("--position latitude", lat, -90.0, 90.0)
    in_range("--position longitude", lon, -180.0, 360.0)
    positive("--position altitude", alt)
    return lat, lon, alt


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
