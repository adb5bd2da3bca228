"""``seacam attitude estimate``: camera roll, pitch and yaw of images from their skyline.

Images are a sequence taken from one position: the first searches yaw globally (unless
``--yaw-deg`` is given), each next one tracks from the previous estimate. One CSV row per
image, written atomically after every image, so an interrupted run resumes where it
stopped; a bad image is reported and skipped (the run then ends with exit code 2).
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path
from typing import List, Optional

import numpy as np
import typer

from seacam import __version__
from seacam.cli.options import DSM_SURFACE_HELP, dsm_surface_choice, parse_numbers
from seacam.io import atomic_write_bytes, atomic_write_text, csv_text, dumps_json
from seacam.errors import BadInputError, SeacamError
from seacam.io.images import read_image
from seacam.geometry import DEFAULT_REFRACTION, camera_attitude, load_camera
from seacam.geometry.camera import Camera
from seacam.validate import in_range, positive

__all__ = ["register", "estimate_images", "setup_scene", "load_image", "detect", "write_skyline_plot",
           "CSV_HEADER"]

CSV_HEADER = ["file", "roll_deg", "pitch_deg", "yaw_deg", "residual_px", "n_points", "yaw_observable",
              "yaw_uniqueness", "mode", "seconds", "detect_seconds"]


# ----------------------------------------------------------------------- shared steps
def setup_scene(dsm_path: Path, camera_name: str, position: str, n_lines: int, refraction: float,
                dsm_surface: str = "auto"):
    """(dsm, spec, camera with zero attitude, skyline elements) for a fixed position;
    ``dsm_surface``: what the DSM's values are (``--dsm-surface``)."""
    from seacam.terrain import read_dsm
    from seacam.terrain.skyline_elements import SkylineConfig, skyline_elements

    lat, lon, alt = parse_numbers("--position", position, 3)
    in_range("--position latitude", lat, -90.0, 90.0)
    positive("--position altitude", alt)
    spec = load_camera(camera_name)
    dsm = read_dsm(dsm_path, surface=dsm_surface_choice(dsm_surface))
    elements = skyline_elements(dsm, lat, lon, alt, SkylineConfig(n_lines=n_lines, refraction=refraction))
    camera = Camera.from_pose(spec, lat, lon, alt, camera_attitude(0.0, 0.0, 0.0), refraction)
    return dsm, spec, camera, elements


def load_image(path: Path, spec) -> np.ndarray:
    """An image as stored (grey or BGR, 8 or 16 bit); BadInputError if unreadable or of the
    wrong size for the camera ``spec``."""
    return read_image(path, (spec.intrinsics.width, spec.intrinsics.height))


def detect(image: np.ndarray, method: str, where: str):
    """The skyline in an image (seacam.attitude.skyline)."""
    from seacam.attitude.skyline import SkylineDetectConfig, detect_skyline

    return detect_skyline(image, SkylineDetectConfig(method=method), where=where)


def write_skyline_plot(path: Path, image: np.ndarray, detected, synthetic_pixels: np.ndarray,
                       title: str = "", max_width_px: int = 1600) -> Path:
    """The image with its detected skyline (line) and synthetic skyline (red dots), fig. 3.9,
    and below it a full-resolution close-up of the middle of the skyline.

    ``synthetic_pixels`` (M, 2) and the detected skyline are in full-image pixels; the
    overview is scaled to at most ``max_width_px`` wide. Written atomically as PNG.
    """
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grey = image if image.ndim == 2 else image[..., :3].mean(axis=2)
    height, width = grey.shape
    step = max(1, int(math.ceil(width / max_width_px)))
    small = grey[::step, ::step]
    inch_w = small.shape[1] / 100
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(inch_w, small.shape[0] / 100 + inch_w / 3 + 0.6), dpi=100,
                                         gridspec_kw={"height_ratios": [small.shape[0] / small.shape[1], 1 / 3]})

    def draw(axes, extent, marker_size, line_width):
        if detected is not None:
            axes.plot(detected.columns, detected.rows, color="#00e5ff", linewidth=line_width, label="detected skyline")
        if len(synthetic_pixels):
            axes.plot(synthetic_pixels[:, 0], synthetic_pixels[:, 1], "o", color="red", markersize=marker_size,
                      label="synthetic skyline (DSM elements)")
        axes.set_xlim(extent[0], extent[1])
        axes.set_ylim(extent[3], extent[2])
        axes.set_axis_off()

    top.imshow(small, cmap="gray", extent=(-0.5, width - 0.5, height - 0.5, -0.5), interpolation="bilinear")
    draw(top, (-0.5, width - 0.5, -0.5, height - 0.5), 1.6, 0.8)
    top.legend(loc="lower right", fontsize=8, framealpha=0.8)
    if title:
        top.set_title(title, fontsize=9)
    # Close-up: a sixth of the width around the middle column, at full resolution.
    half_w = max(20, width // 12)
    centre = width // 2
    row = np.nan
    if detected is not None and len(detected.columns):
        row = float(np.interp(centre, detected.columns, detected.rows))
    if not math.isfinite(row):
        row = height / 2.0
    half_h = half_w / 3.0
    c0, c1 = max(0, centre - half_w), min(width, centre + half_w)
    r0, r1 = int(max(0, row - half_h)), int(min(height, row + half_h))
    bottom.imshow(grey[r0:r1, c0:c1], cmap="gray", extent=(c0 - 0.5, c1 - 0.5, r1 - 0.5, r0 - 0.5),
                  interpolation="nearest")
    draw(bottom, (c0 - 0.5, c1 - 0.5, r0 - 0.5, r1 - 0.5), 4.0, 1.5)
    bottom.set_title(f"close-up, full resolution: columns {c0}-{c1}, rows {r0}-{r1}", fontsize=8)
    figure.tight_layout(pad=0.3)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    plt.close(figure)
    atomic_write_bytes(Path(path), buffer.getvalue())
    return Path(path)


def _row_cells(file: str, row: dict) -> list:
    yaw = row["yaw_deg"]
    uniqueness = row["yaw_uniqueness"]
    return [file, row["roll_deg"], row["pitch_deg"], "" if yaw is None else yaw, row["residual_px"],
            row["n_points"], "true" if row["yaw_observable"] else "false",
            "" if uniqueness is None else uniqueness, row["mode"], row["seconds"], row["detect_seconds"]]


def _read_previous(out: Path) -> list[dict]:
    """Rows of an earlier (interrupted) run of the same output, to resume."""
    with out.open(newline="") as stream:
        reader = csv.DictReader(stream)
        if [h.strip() for h in (reader.fieldnames or [])] != CSV_HEADER:
            raise BadInputError("--out", f"{out} exists and is not an estimate table (use --force to overwrite)")
        rows = []
        for line, record in enumerate(reader, start=2):
            try:
                yaw = record["yaw_deg"].strip()
                uniqueness = record["yaw_uniqueness"].strip()
                rows.append({
                    "file": record["file"],
                    "roll_deg": float(record["roll_deg"]), "pitch_deg": float(record["pitch_deg"]),
                    "yaw_deg": float(yaw) if yaw else None, "residual_px": float(record["residual_px"]),
                    "n_points": int(record["n_points"]),
                    "yaw_observable": record["yaw_observable"].strip() == "true",
                    "yaw_uniqueness": float(uniqueness) if uniqueness else None, "mode": record["mode"],
                    "seconds": float(record["seconds"]), "detect_seconds": float(record["detect_seconds"]),
                })
            except (ValueError, KeyError, AttributeError):
                raise BadInputError("--out", "unreadable row (use --force to start over)", f"{out}:{line}") from None
    return rows


def estimate_images(images, dsm: Path, camera: str, position: str, out: Path, *, init_roll_deg=0.0,
                    init_pitch_deg=0.0, yaw_deg=None, skylines=None, n_lines=2000,
                    refraction=DEFAULT_REFRACTION, plot: Path | None = None, force=False,
                    method="auto", progress=True, config=None, dsm_surface="auto") -> dict:
    """Run the estimate over a sequence of images; see the command's help. Returns a summary
    with the rows (as written) and the failed images."""
    from seacam.attitude.estimator.estimate import AttitudeEstimator, AttitudeGuess, EstimateConfig, synthetic_skyline

    images = [Path(p) for p in images]
    if not images:
        raise BadInputError("IMAGES", "give at least one image")
    if skylines and len(skylines) != len(images):
        raise BadInputError("--skyline", f"give one per image: {len(skylines)} for {len(images)} images")
    out = Path(out)
    previous = _read_previous(out) if out.exists() and not force else []
    _, spec, cam, elements = setup_scene(dsm, camera, position, n_lines, refraction, dsm_surface)
    config = config or EstimateConfig()
    estimator = AttitudeEstimator(elements, cam, config)
    done = {row["file"]: row for row in previous}
    rows = list(previous)
    failed: list[dict] = []
    guess = AttitudeGuess(init_roll_deg, init_pitch_deg, yaw_deg, yaw_known=yaw_deg is not None)
    if previous and yaw_deg is None:
        last = previous[-1]
        guess = AttitudeGuess(last["roll_deg"], last["pitch_deg"], last["yaw_deg"])
    manifest = {
        "command": "seacam attitude estimate", "seacam_version": __version__, "dsm": str(dsm),
        "camera": camera, "position": position, "n_lines": n_lines, "refraction": refraction,
        "init_roll_deg": init_roll_deg, "init_pitch_deg": init_pitch_deg, "yaw_deg": yaw_deg,
        "detector": method, "dsm_surface": dsm_surface, "dsm_sigma_cells": config.dsm_sigma_cells,
        "dsm_roughness_factor": config.dsm_roughness_factor, "images": [str(p) for p in images],
    }
    todo = [(i, p) for i, p in enumerate(images) if str(p) not in done]

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    console = Console(stderr=True)
    with Progress(TextColumn("estimate"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                  console=console, disable=not progress or len(todo) < 2) as bar:
        task = bar.add_task("estimate", total=len(todo))
        for index, path in todo:
            try:
                image = None
                start = time.perf_counter()
                if skylines:
                    from seacam.attitude.skyline import read_skyline_csv

                    detected = read_skyline_csv(skylines[index], (spec.intrinsics.width, spec.intrinsics.height))
                    if plot is not None:
                        image = load_image(path, spec)
                else:
                    image = load_image(path, spec)
                    detected = detect(image, method, str(path))
                detect_seconds = time.perf_counter() - start
                try:
                    result = estimator.estimate(detected, guess)
                except BadInputError as error:
                    raise BadInputError(error.field, error.problem, str(path)) from None
                row = {"file": str(path), **result.as_row(), "mode": result.mode,
                       "detect_seconds": round(detect_seconds, 5)}
                rows.append(row)
                done[str(path)] = row
                if yaw_deg is None:
                    guess = AttitudeGuess.from_estimate(result)
                else:
                    guess = AttitudeGuess(result.roll_deg, result.pitch_deg, yaw_deg, yaw_known=True)
                atomic_write_text(out, csv_text(CSV_HEADER, [_row_cells(r["file"], r) for r in rows]))
                if plot is not None:
                    if image is None:
                        image = load_image(path, spec)
                    pixels = synthetic_skyline(elements, cam.with_attitude(result.ned_from_camera))
                    yaw_text = f"{result.yaw_deg:.3f}" if result.yaw_observable else "unobservable"
                    write_skyline_plot(Path(plot) / f"{path.stem}_skyline.png", image, detected, pixels,
                                       f"{path.name}: roll {result.roll_deg:.3f}, pitch {result.pitch_deg:.3f}, "
                                       f"yaw {yaw_text} deg; residual {result.residual_px:.2f} px")
            except SeacamError as error:
                failed.append({"file": str(path), "error": str(error)})
                if len(images) > 1:  # a single image's failure is the final error line
                    console.print(f"seacam: skipped {path}: {error}", markup=False, highlight=False)
            bar.advance(task)
    if not rows:  # nothing estimated: still a table (header only), never a missing file
        atomic_write_text(out, csv_text(CSV_HEADER, []))
    atomic_write_text(out.with_name(out.name + ".manifest.json"),
                      dumps_json({**manifest, "failed": failed}) + "\n")
    return {"out": str(out), "rows": [r for r in rows if r["file"] in {str(p) for p in images}],
            "failed": failed, "resumed": len(previous)}


# ----------------------------------------------------------------------------- command
def register(app: typer.Typer) -> None:
    @app.command("estimate")
    def estimate_command(
        images: List[Path] = typer.Argument(..., help="Images in sequence order (one position)."),
        dsm: Path = typer.Option(..., "--dsm", help="DSM GeoTIFF (any projected CRS) or SRTM .hgt tile."),
        camera: str = typer.Option(..., "--camera", help="Built-in camera name or camera TOML."),
        position: str = typer.Option(..., "--position", help="Camera LAT,LON,ALT (degrees, metres above the sea)."),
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
    ) -> None:
        """Camera roll, pitch and yaw of each image from its skyline and a DSM (thesis ch. 3)."""
        if yaw_deg is not None and not math.isfinite(yaw_deg):
            raise BadInputError("--yaw-deg", f"must be finite, got {yaw_deg!r}")
        from seacam.attitude.estimator.types import EstimateConfig

        summary = estimate_images(images, dsm, camera, position, out, init_roll_deg=init_roll_deg,
                                  init_pitch_deg=init_pitch_deg, yaw_deg=yaw_deg, skylines=skyline,
                                  n_lines=n_lines, refraction=refraction, plot=plot, force=force,
                                  method=method, dsm_surface=dsm_surface,
                                  config=EstimateConfig(dsm_sigma_cells=0.0, dsm_roughness_factor=0.0)
                                  if equal_weights else None)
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
