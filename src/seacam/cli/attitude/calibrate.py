"""``seacam attitude calibrate``: focal lengths (k1) and mount rotation from a pan-tilt sweep."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from seacam import __version__
from seacam.cli.options import DSM_SURFACE_HELP
from seacam.io import atomic_write_text, check_writable, dumps_json, read_csv_rows
from seacam.errors import BadInputError, SeacamError
from seacam.geometry import DEFAULT_REFRACTION

__all__ = ["register", "read_sweep", "calibrate_images"]


def read_sweep(path: Path) -> dict[str, tuple[float, float]]:
    """The sweep CSV: ``file, pan_deg, tilt_deg`` per image -> {file: (pan, tilt)}."""
    path = Path(path)
    if not path.is_file():
        raise BadInputError("--sweep", "file not found", str(path))
    rows = read_csv_rows(path, ["pan_deg", "tilt_deg"], text=("file",))
    return {row["file"]: (row["pan_deg"], row["tilt_deg"]) for row in rows}


def _lookup(sweep: dict, image: Path):
    for key in (str(image), image.name):
        if key in sweep:
            return sweep[key]
    raise BadInputError("--sweep", f"has no row for image {image.name!r}")


def calibrate_images(images, dsm, camera, position, sweep_path, *, fit_k1=False, n_lines=2000,
                     refraction=DEFAULT_REFRACTION, method="auto", progress=True,
                     dsm_surface="auto") -> tuple[dict, str]:
    """Detect each image's skyline and fit the sweep; returns (report, camera TOML text)."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    from seacam.attitude.calibration import CalibrationConfig, calibrate_sweep
    from seacam.cli.attitude.estimate import detect, load_image, setup_scene

    images = [Path(p) for p in images]
    if len(images) < 2:
        raise BadInputError("IMAGES", f"give at least 2 images of the sweep, got {len(images)}")
    sweep = read_sweep(sweep_path)
    angles = [_lookup(sweep, p) for p in images]
    _, spec, cam, elements = setup_scene(dsm, camera, position, n_lines, refraction, dsm_surface)
    skylines, used, failed = [], [], []
    console = Console(stderr=True)
    with Progress(TextColumn("skylines"), BarColumn(), MofNCompleteColumn(), console=console,
                  disable=not progress) as bar:
        task = bar.add_task("skylines", total=len(images))
        for path, angle in zip(images, angles):
            try:
                skylines.append(detect(load_image(path, spec), method, str(path)))
                used.append((path, angle))
            except SeacamError as error:
                failed.append({"file": str(path), "error": str(error)})
                console.print(f"seacam: skipped {path}: {error}", markup=False, highlight=False)
            bar.advance(task)
    if len(used) < 2:
        raise BadInputError("IMAGES", f"fewer than 2 images with a skyline ({len(failed)} failed)")
    result = calibrate_sweep(skylines, [a for _, (a, _) in used], [b for _, (_, b) in used], elements, cam,
                             CalibrationConfig(fit_k1=fit_k1))
    yaw, pitch, roll = result.mount_deg
    report = {
        "command": "seacam attitude calibrate", "seacam_version": __version__,
        "camera": camera, "dsm": str(dsm), "position": position, "sweep": str(sweep_path),
        "fx_px": result.intrinsics.fx, "fy_px": result.intrinsics.fy,
        "cx_px": result.intrinsics.cx, "cy_px": result.intrinsics.cy,
        "k1": result.distortion.k1 if fit_k1 else None,
        "start_fx_px": spec.intrinsics.fx, "start_fy_px": spec.intrinsics.fy,
        "mount_yaw_deg": yaw, "mount_pitch_deg": pitch, "mount_roll_deg": roll,
        "residual_px": result.residual_px, "rms_px": result.rms_px,
        "initial_residual_px": result.initial_residual_px, "n_points": result.n_points,
        "n_images": len(used),
        "images": [{"file": str(p), "pan_deg": a, "tilt_deg": b, "residual_px": float(r)}
                   for (p, (a, b)), r in zip(used, result.per_image_residual_px)],
        "failed": failed,
    }
    toml = result.camera_toml(f"{spec.name} (calibrated)")
    return report, toml


def register(app: typer.Typer) -> None:
    @app.command("calibrate")
    def calibrate_command(
        images: List[Path] = typer.Argument(..., help="Images of the sweep."),
        dsm: Path = typer.Option(..., "--dsm", help="DSM GeoTIFF (any projected CRS) or SRTM .hgt tile."),
        camera: str = typer.Option(..., "--camera", help="Starting camera: built-in name or TOML."),
        position: str = typer.Option(..., "--position", help="Camera LAT,LON,ALT (degrees, metres above the sea)."),
        sweep: Path = typer.Option(..., "--sweep", help="CSV: file, pan_deg, tilt_deg per image (PTU readings)."),
        out: Path = typer.Option(..., "--out", help="Calibrated camera TOML to write."),
        report: Optional[Path] = typer.Option(None, "--report", help="JSON report (default: --out with .json)."),
        fit_k1: bool = typer.Option(False, "--fit-k1", help="Also fit the radial distortion k1."),
        n_lines: int = typer.Option(2000, "--n-lines", help="Skyline profiles over 360 deg (3.2.1)."),
        refraction: float = typer.Option(DEFAULT_REFRACTION, "--refraction", help="Refraction coefficient k (0: none)."),
        dsm_surface: str = typer.Option("auto", "--dsm-surface", help=DSM_SURFACE_HELP),
        method: str = typer.Option("auto", "--method", help="Skyline detector: auto, threshold or sea."),
        json_out: bool = typer.Option(False, "--json", help="Print the report as JSON on stdout."),
        force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
    ) -> None:
        """Fit fx, fy (and k1) and the mount rotation wRp (eq. 3.12) to a pan-tilt sweep (3.3.3)."""
        report_path = report or out.with_suffix(".json")
        check_writable(out, force)
        check_writable(report_path, force, "--report")
        summary, toml = calibrate_images(images, dsm, camera, position, sweep, fit_k1=fit_k1,
                                         n_lines=n_lines, refraction=refraction, method=method,
                                         dsm_surface=dsm_surface)
        atomic_write_text(out, toml)
        summary["out"] = str(out)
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
