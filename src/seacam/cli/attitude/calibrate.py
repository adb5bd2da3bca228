"""``seacam attitude calibrate``: focal lengths (k1) and mount rotation from a pan-tilt sweep.

Each image's skyline is detected on the batch runner into ``<out stem>_skylines.csv``
(``--workers``/``--scheduler``; an interrupted run resumes its detection), then all are
fitted at once (seacam.attitude.runs.calibrate_images).
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from seacam.cli import options as opt
from seacam.errors import BadInputError
from seacam.io import atomic_write_text, check_writable, dumps_json

__all__ = ["register"]


def register(app: typer.Typer) -> None:
    @app.command("calibrate")
    def calibrate_command(
        images: List[Path] = typer.Argument(..., help="Images of the sweep."),
        dsm: Path = opt.dsm_option(),
        camera: str = opt.camera_option(help="Starting camera: a built-in name (seacam camera list) or a camera "
                                             "TOML file."),
        position: str = opt.position_option(),
        sweep: Path = typer.Option(..., "--sweep", metavar="FILE.csv",
                                   help="CSV: file, pan_deg, tilt_deg per image (PTU readings)."),
        out: Path = opt.out_option("Calibrated camera TOML to write.", required=True),
        report: Optional[Path] = opt.out_option("JSON report (default: --out with .json).", flag="--report"),
        fit_k1: bool = typer.Option(False, "--fit-k1", help="Also fit the radial distortion k1."),
        n_lines: int = opt.number_option(2000, "--n-lines", "Skyline profiles over 360 deg (3.2.1).", 8, 36_000),
        refraction: float = opt.refraction_option(),
        dsm_surface: str = opt.dsm_surface_option(),
        method: str = typer.Option("auto", "--method", help="Skyline detector: auto, threshold or sea.",
                                   metavar="auto|threshold|sea"),
        json_out: bool = opt.json_option(),
        force: bool = typer.Option(False, "--force", help="Overwrite existing outputs (and detect every skyline again)."),
        workers: Optional[int] = opt.workers_option(),
        scheduler: Optional[str] = opt.scheduler_option(),
    ) -> None:
        """Fit fx, fy (and k1) and the mount rotation wRp (eq. 3.12) to a pan-tilt sweep (3.3.3)."""
        from seacam.attitude.runs import calibrate_images, read_sweep, skylines_path
        from seacam.terrain import read_dsm

        opt.choice("--method", method, ("auto", "threshold", "sea"))
        where = opt.parse_position(position)
        options = opt.batch_options(workers, scheduler, force, "skylines")
        report_path = report or out.with_suffix(".json")
        check_writable(out, force)
        check_writable(report_path, force, "--report")
        angles = read_sweep(sweep)
        spec = opt.load_camera_option(camera)
        grid = read_dsm(dsm, surface=dsm_surface)
        with opt.interruption_reported():
            summary, toml = calibrate_images(images, grid, spec, where, angles, skylines_path(out), fit_k1=fit_k1,
                                             n_lines=n_lines, refraction=refraction, method=method, options=options)
        atomic_write_text(out, toml)
        summary.update(sweep=str(sweep), out=str(out))
        atomic_write_text(report_path, dumps_json(summary) + "\n")
        if json_out:
            typer.echo(dumps_json(summary))
        else:
            k1 = "" if summary["k1"] is None else f", k1 {summary['k1']:.5f}"
            typer.echo(f"fx {summary['fx_px']:.2f} px, fy {summary['fy_px']:.2f} px{k1}; mount yaw "
                       f"{summary['mount_yaw_deg']:.4f}, pitch {summary['mount_pitch_deg']:.4f}, roll "
                       f"{summary['mount_roll_deg']:.4f} deg; residual {summary['residual_px']:.3f} px "
                       f"(from {summary['initial_residual_px']:.2f}) over {summary['n_images']} images")
            typer.echo(f"wrote {out} and {report_path}")
        if summary["failed"]:
            raise BadInputError("IMAGES", f"{len(summary['failed'])} of {len(images)} images had no usable "
                                f"skyline; first: {summary['failed'][0]['error']}")
