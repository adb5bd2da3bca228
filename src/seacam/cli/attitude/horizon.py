"""``seacam attitude horizon``: the skyline or sea horizon of frames, one CSV row per column.

Frames are image files, folders (their images in name order) or videos. With ``--camera``
and the camera's height (``--altitude-m`` with ``--lat-deg``, ``--position``, or per frame
from ``--poses`` / ``--ulog``, which also give each frame's yaw) each frame's camera roll
and pitch from its (sea) horizon go to a second CSV, ``<out stem>_attitude.csv``. A bad
frame, or one the pose table does not cover, is reported and skipped (the run then ends
with exit code 2 after writing the others); each frame is kept as it finishes, so an
interrupted run resumes where it stopped: frames already in ``--out`` are skipped unless
``--force``, and a rerun under other settings is refused.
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
    @app.command("horizon")
    @opt.old_spellings({"--altitude": "--altitude-m", "--plot": "--plot-dir"})
    @opt.frame_pose_options
    def horizon_command(
        images: List[Path] = typer.Argument(..., help="Images (grey or colour, 8 or 16 bit), folders of them "
                                                      "(name order) or videos."),
        out: Path = opt.out_option("CSV: file, column, row, confidence (one row per column).", required=True),
        method: str = typer.Option("auto", "--method", help="auto, threshold (thesis 3.2.2, terrain) or sea.",
                                   metavar="auto|threshold|sea"),
        threshold: Optional[float] = opt.number_option(
            None, "--threshold", "Manual step threshold of the thesis method: step between adjacent rows of the "
            "blurred ~1152 px wide copy, 0-1 intensity scale (default: Otsu).", 0.0, 1.0, open_low=True),
        camera: Optional[str] = opt.camera_option(required=False, help=opt.CAMERA_HELP + " With the camera's "
                                                  "height: roll and pitch too."),
        altitude_m: Optional[float] = opt.number_option(
            None, "--altitude-m", "Camera height above mean sea level, metres (or --position / --poses).",
            0.0, opt.MAX_ALTITUDE_M, open_low=True),
        pose: opt.PoseOptions = None,
        lat_deg: float = opt.number_option(60.0, "--lat-deg", "Latitude for the earth's radius, degrees.",
                                           -90.0, 90.0),
        yaw_deg: float = opt.number_option(0.0, "--yaw-deg", "Yaw held fixed, degrees (a sea horizon cannot give "
                                           "it; --poses give each frame's).", -360.0, 360.0),
        refraction: float = opt.refraction_option(),
        pitch_range_deg: Optional[float] = opt.number_option(
            None, "--pitch-range-deg", "The camera's pitch is within this of its nominal one (level, or each "
            "frame's from --poses/--ulog), degrees: with --camera and its height, the sea horizon is sought only "
            "where such a pitch and the altitude's dip put it (a cloud edge or surf line outside cannot win).",
            0.0, 45.0, open_low=True),
        roll_range_deg: Optional[float] = opt.number_option(
            None, "--roll-range-deg", "The camera's roll is within this of its nominal one, degrees (as "
            "--pitch-range-deg; either alone leaves the other free).", 0.0, 45.0, open_low=True),
        json_out: bool = opt.json_option(),
        force: bool = typer.Option(False, "--force", help="Start over instead of resuming an existing --out."),
        plot_dir: Optional[Path] = plot_dir_option("each frame with its horizon drawn"),
        workers: Optional[int] = opt.workers_option(),
        scheduler: Optional[str] = opt.scheduler_option(),
    ) -> None:
        """The skyline / sea horizon in each frame; roll and pitch with --camera and its height."""
        from seacam.attitude.runs import as_frames, horizon_images

        opt.choice("--method", method, ("auto", "threshold", "sea"))
        position, poses, offset = opt.frame_poses(pose, "roll and pitch")
        if position is not None:
            if altitude_m is not None:
                raise BadInputError("--altitude-m", "give it or --position, not both")
            lat_deg, _, altitude_m = position
        options = opt.batch_options(workers, scheduler, force, "horizon")
        check_outputs(out, plot_dir)
        spec = None if camera is None else opt.load_camera_option(camera)
        frames = as_frames(images)
        with opt.interruption_reported():
            summary = horizon_images(frames, out, method=method, threshold=threshold, spec=spec,
                                     altitude_m=altitude_m, lat_deg=lat_deg, yaw_deg=yaw_deg, refraction=refraction,
                                     plot=plot_dir, poses=poses, time_offset_s=offset,
                                     pitch_range_deg=pitch_range_deg, roll_range_deg=roll_range_deg,
                                     options=options)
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
        report_failed(summary["failed"], len(frames))
