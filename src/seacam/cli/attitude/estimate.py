"""``seacam attitude estimate``: camera roll, pitch and yaw of frames from their skyline.

Frames (image files, folders of images in name order, videos) are a sequence: the first
searches yaw globally (unless ``--yaw-deg`` is given), each next one tracks from the
previous estimate (one chain of the batch runner, so the rows are the same with
``--workers`` or ``--scheduler``). Their position: ``--position`` for all, or per frame
from ``--poses`` (by file name, or by time for a video's frames: ``--time-s`` is the
table-clock time of the video's start) or ``--ulog``; the skyline elements are drawn for
each position. One CSV row per frame, kept as each finishes, so an interrupted run resumes
where it stopped (and refuses to under other settings); a bad frame, or one the pose table
does not cover, is reported and skipped (the run then ends with exit code 2).
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from seacam.cli import options as opt
from seacam.cli.attitude.shared import check_outputs, plot_dir_option, report_failed
from seacam.errors import BadInputError
from seacam.io import dumps_json

__all__ = ["register"]

def register(app: typer.Typer) -> None:
    @app.command("estimate")
    @opt.old_spellings({"--plot": "--plot-dir"})
    @opt.frame_pose_options
    def estimate_command(
        images: List[Path] = typer.Argument(..., help="Images, folders (their images in name order) or videos, "
                                                      "in sequence order."),
        dsm: Path = opt.dsm_option(),
        camera: str = opt.camera_option(),
        pose: opt.PoseOptions = None,
        out: Path = opt.out_option("Result CSV, one row per frame.", required=True),
        init_roll_deg: float = opt.number_option(0.0, "--init-roll-deg", "Starting roll (e.g. IMU), degrees.",
                                                 -180.0, 180.0),
        init_pitch_deg: float = opt.number_option(0.0, "--init-pitch-deg", "Starting pitch, degrees.", -90.0, 90.0),
        yaw_deg: Optional[float] = opt.number_option(None, "--yaw-deg", "Known yaw, degrees: no yaw search.",
                                                     -360.0, 360.0),
        skyline: Optional[List[Path]] = typer.Option(None, "--skyline", metavar="FILE.csv",
                                                     help="Skyline CSV (column,row[,confidence]) instead of "
                                                          "detecting it; once per frame, in order."),
        n_lines: int = opt.number_option(2000, "--n-lines", "Skyline profiles over 360 deg (3.2.1).", 8, 36_000),
        refraction: float = opt.refraction_option(),
        dsm_surface: str = opt.dsm_surface_option(),
        equal_weights: bool = typer.Option(False, "--equal-weights",
                                           help="Weigh every skyline point alike (the thesis) instead of by the "
                                                "error the DSM's cell and relief leave at its distance."),
        max_residual_px: float = opt.number_option(
            5.0, "--max-residual-px", "A fit whose RMS residual exceeds the larger of this and 4 times what "
            "the detector and the DSM's cell allow (with its median point off too) is rejected: reported as "
            "failed, not written (docs/attitude.md says how it was chosen), px.", 0.001, 1e6),
        method: str = typer.Option("auto", "--method", help="Skyline detector: auto, threshold or sea.",
                                   metavar="auto|threshold|sea"),
        json_out: bool = opt.json_option(),
        plot_dir: Optional[Path] = plot_dir_option("each frame with its detected and synthetic skylines"),
        force: bool = typer.Option(False, "--force", help="Start over instead of resuming an existing --out."),
        workers: Optional[int] = opt.workers_option(),
        scheduler: Optional[str] = opt.scheduler_option(),
    ) -> None:
        """Camera roll, pitch and yaw of each frame from its skyline and a DSM (thesis ch. 3)."""
        from seacam.attitude.estimator.types import EstimateConfig
        from seacam.attitude.runs import as_frames, estimate_images
        from seacam.terrain import read_dsm

        opt.choice("--method", method, ("auto", "threshold", "sea"))
        position, poses, offset = opt.frame_poses(pose, "the attitude")
        if position is None and poses is None:
            raise BadInputError("--position", "give the camera's position (or --poses or --ulog)")
        options = opt.batch_options(workers, scheduler, force, "estimate")
        check_outputs(out, plot_dir)
        spec = opt.load_camera_option(camera)
        frames = as_frames(images)
        grid = read_dsm(dsm, surface=dsm_surface)
        weights = {"dsm_sigma_cells": 0.0, "dsm_roughness_factor": 0.0} if equal_weights else {}
        config = EstimateConfig(max_residual_px=max_residual_px,
                                doubtful_residual_px=min(EstimateConfig.doubtful_residual_px, max_residual_px),
                                **weights)
        with opt.interruption_reported():
            summary = estimate_images(frames, grid, spec, position, out, poses=poses, time_offset_s=offset,
                                      init_roll_deg=init_roll_deg, init_pitch_deg=init_pitch_deg, yaw_deg=yaw_deg,
                                      skylines=skyline, n_lines=n_lines, refraction=refraction, plot=plot_dir,
                                      method=method, config=config, options=options)
        if json_out:
            typer.echo(dumps_json(summary))
        else:
            for row in summary["rows"]:
                yaw = "unobservable" if row["yaw_deg"] is None else f"{row['yaw_deg']:.4f}"
                typer.echo(f"{Path(row['file']).name}: roll {row['roll_deg']:.4f}  pitch {row['pitch_deg']:.4f}  "
                           f"yaw {yaw}  (residual {row['residual_px']:.2f} px, {row['n_points']} points, "
                           f"{row['mode']}, {1e3 * row['seconds']:.1f} ms)"
                           + ("" if row.get("verdict", "ok") == "ok" else f"  {row['verdict']}: {row['verdict_reason']}"))
            typer.echo(f"wrote {summary['out']}")
        report_failed(summary["failed"], len(frames))
