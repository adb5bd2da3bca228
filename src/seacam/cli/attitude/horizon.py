"""``seacam attitude horizon``: the skyline or sea horizon of images, one CSV row per column.

With ``--camera`` and ``--altitude`` each image's camera roll and pitch from its (sea)
horizon go to a second CSV, ``<out stem>_attitude.csv``. A bad image is reported and
skipped (the run then ends with exit code 2 after writing the others); each image is kept
as it finishes, so an interrupted run resumes where it stopped: images already in
``--out`` are skipped unless ``--force``, and a rerun under other settings is refused.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import List, Optional

import typer

from seacam.cli.attitude.shared import SCHEDULER_HELP, WORKERS_HELP, batch_options, interruption_reported
from seacam.errors import BadInputError
from seacam.io import dumps_json

__all__ = ["register"]


def register(app: typer.Typer) -> None:
    @app.command("horizon")
    def horizon_command(
        images: List[Path] = typer.Argument(..., help="Images (grey or colour, 8 or 16 bit)."),
        out: Path = typer.Option(..., "--out", help="CSV: file, column, row, confidence (one row per column)."),
        method: str = typer.Option("auto", "--method", help="auto, threshold (thesis 3.2.2, terrain) or sea."),
        threshold: Optional[float] = typer.Option(None, "--threshold",
                                                  help="Manual step threshold of the thesis method: step "
                                                       "between adjacent rows of the blurred ~1152 px wide "
                                                       "copy, 0-1 intensity scale (default: Otsu)."),
        camera: Optional[str] = typer.Option(None, "--camera", help="Camera name or TOML: roll and pitch too."),
        altitude: Optional[float] = typer.Option(None, "--altitude", help="Camera height above the sea, metres."),
        lat_deg: float = typer.Option(60.0, "--lat-deg", help="Latitude for the earth's radius, degrees."),
        yaw_deg: float = typer.Option(0.0, "--yaw-deg", help="Yaw held fixed (a sea horizon cannot give it)."),
        refraction: Optional[float] = typer.Option(None, "--refraction", help="Refraction coefficient k (0.13)."),
        json_out: bool = typer.Option(False, "--json", help="Machine-readable summary on stdout."),
        force: bool = typer.Option(False, "--force", help="Start over instead of resuming an existing --out."),
        plot: Optional[Path] = typer.Option(None, "--plot", help="Folder for each image with its horizon drawn."),
        workers: Optional[int] = typer.Option(None, "--workers", help=WORKERS_HELP),
        scheduler: Optional[str] = typer.Option(None, "--scheduler", help=SCHEDULER_HELP),
    ) -> None:
        """The skyline / sea horizon in each image; roll and pitch with --camera and --altitude."""
        if threshold is not None and not math.isfinite(threshold):
            raise BadInputError("--threshold", f"must be finite, got {threshold!r}")
        from seacam.attitude.runs import horizon_images
        from seacam.geometry import DEFAULT_REFRACTION, load_camera

        options = batch_options(workers, scheduler, force, "horizon")
        with interruption_reported():
            summary = horizon_images(images, out, method=method, threshold=threshold,
                                     spec=None if camera is None else load_camera(camera), altitude_m=altitude,
                                     lat_deg=lat_deg, yaw_deg=yaw_deg,
                                     refraction=DEFAULT_REFRACTION if refraction is None else refraction,
                                     plot=plot, options=options)
        if json_out:
            typer.echo(dumps_json(summary))
        else:
            for item in summary["images"]:
                line = (f"{Path(item['file']).name}: {item['method']} (quality {item['quality']:.2f}), "
                        f"{item['n_columns']} columns")
                if "roll_deg" in item:
                    line += (f"; roll {item['roll_deg']:.4f}  pitch {item['pitch_deg']:.4f} deg "
                             f"(residual {item['residual_px']:.2f} px)")
                typer.echo(line)
            if summary["resumed"]:
                typer.echo(f"kept {summary['resumed']} images from the earlier run")
            typer.echo(f"wrote {summary['out']}" + (f" and {summary['attitude_out']}" if summary["attitude_out"] else ""))
        if summary["failed"]:
            first = summary["failed"][0]
            raise BadInputError("IMAGES", f"{len(summary['failed'])} of {len(images)} images failed; "
                                          f"first: {first['error']}")
