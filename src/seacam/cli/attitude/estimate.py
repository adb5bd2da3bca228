"""``seacam attitude estimate``: camera roll, pitch and yaw of images from their skyline.

Images are a sequence taken from one position: the first searches yaw globally (unless
``--yaw-deg`` is given), each next one tracks from the previous estimate (one chain of the
batch runner, so the rows are the same with ``--workers`` or ``--scheduler``). One CSV row
per image, kept as each image finishes, so an interrupted run resumes where it stopped
(and refuses to under other settings); a bad image is reported and skipped (the run then
ends with exit code 2).
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from seacam.cli import options as opt
from seacam.cli.attitude.shared import SCHEDULER_HELP, WORKERS_HELP, batch_options, interruption_reported
from seacam.cli.options import DSM_SURFACE_HELP, dsm_surface_choice
from seacam.errors import BadInputError
from seacam.geometry import DEFAULT_REFRACTION
from seacam.io import dumps_json

__all__ = ["register"]

def register(app: typer.Typer) -> None:
    @app.command("estimate")
    def estimate_command(
        images: List[Path] = typer.Argument(..., help="Images in sequence order (one position)."),
        dsm: Path = typer.Option(..., "--dsm", help="DSM GeoTIFF (any projected CRS) or SRTM .hgt tile."),
        camera: str = typer.Option(..., "--camera", help="Built-in camera name or camera TOML."),
        position: str = typer.Option(..., "--position",
                                     help="Camera LAT,LON,ALT: degrees, degrees, metres above mean sea level."),
        out: Path = typer.Option(..., "--out", help="Result CSV, one row per image."),
        init_roll_deg: float = typer.Option(0.0, "--init-roll-deg", help="Starting roll (e.g. IMU), degrees."),
        init_pitch_deg: float = typer.Option(0.0, "--init-pitch-deg", help="Starting pitch, degrees."),
        yaw_deg: Optional[float] = typer.Option(None, "--yaw-deg", help="Known yaw, degrees: no yaw search."),
        skyline: Optional[List[Path]] = typer.Option(None, "--skyline",
                                                     help="Skyline CSV (column,row[,confidence]) instead of "
                                                          "detecting it; once per image, in order."),
        n_lines: int = typer.Option(2000, "--n-lines", help="Skyline profiles over 360 deg (3.2.1)."),
        refraction: float = typer.Option(DEFAULT_REFRACTION, "--refraction", help="Refraction coefficient k (0: none)."),
        dsm_surface: str = typer.Option("auto", "--dsm-surface", help=DSM_SURFACE_HELP),
        equal_weights: bool = typer.Option(False, "--equal-weights",
                                           help="Weigh every skyline point alike (the thesis) instead of by the "
                                                "error the DSM's cell and relief leave at its distance."),
        method: str = typer.Option("auto", "--method", help="Skyline detector: auto, threshold or sea."),
        json_out: bool = typer.Option(False, "--json", help="Machine-readable summary on stdout."),
        plot: Optional[Path] = typer.Option(None, "--plot", help="Folder for images with detected and synthetic skylines."),
        force: bool = typer.Option(False, "--force", help="Start over instead of resuming an existing --out."),
        workers: Optional[int] = typer.Option(None, "--workers", help=WORKERS_HELP),
        scheduler: Optional[str] = typer.Option(None, "--scheduler", help=SCHEDULER_HELP),
    ) -> None:
        """Camera roll, pitch and yaw of each image from its skyline and a DSM (thesis ch. 3)."""
        from seacam.attitude.estimator.types import EstimateConfig
        from seacam.attitude.runs import estimate_images
        from seacam.geometry import load_camera
        from seacam.terrain import read_dsm

        where = opt.parse_position(position)
        options = batch_options(workers, scheduler, force, "estimate")
        spec = load_camera(camera)
        grid = read_dsm(dsm, surface=dsm_surface_choice(dsm_surface))
        config = EstimateConfig(dsm_sigma_cells=0.0, dsm_roughness_factor=0.0) if equal_weights else None
        with interruption_reported():
            summary = estimate_images(images, grid, spec, where, out, init_roll_deg=init_roll_deg,
                                      init_pitch_deg=init_pitch_deg, yaw_deg=yaw_deg, skylines=skyline,
                                      n_lines=n_lines, refraction=refraction, plot=plot, method=method,
                                      config=config, options=options)
        if json_out:
            typer.echo(dumps_json(summary))
        else:
            for row in summary["rows"]:
                yaw = "unobservable" if row["yaw_deg"] is None else f"{row['yaw_deg']:.4f}"
                typer.echo(f"{Path(row['file']).name}: roll {row['roll_deg']:.4f}  pitch {row['pitch_deg']:.4f}  "
                           f"yaw {yaw}  (residual {row['residual_px']:.2f} px, {row['n_points']} points, "
                           f"{row['mode']}, {1e3 * row['seconds']:.1f} ms)")
            typer.echo(f"wrote {summary['out']}")
        if summary["failed"]:
            first = summary["failed"][0]
            if len(images) == 1:
                raise BadInputError("IMAGES", first["error"])
            raise BadInputError("IMAGES", f"{len(summary['failed'])} of {len(images)} images failed; first: {first['error']}")
