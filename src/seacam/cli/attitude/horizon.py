"""``seacam attitude horizon``: the skyline or sea horizon of images, one CSV row per column.

With ``--camera`` and ``--altitude`` each image's camera roll and pitch from its (sea)
horizon go to a second CSV, ``<out stem>_attitude.csv``. A bad image is reported and
skipped (the run then ends with exit code 2 after writing the others); the outputs are
rewritten atomically as the batch goes, so an interrupted run resumes where it stopped:
images already in ``--out`` are skipped unless ``--force``.
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path
from typing import List, Optional

import cv2
import numpy as np
import typer

from seacam import __version__
from seacam.io import atomic_write_bytes, atomic_write_text, csv_text, dumps_json
from seacam.io.images import read_image
from seacam.errors import BadInputError, SeacamError

__all__ = ["register", "horizon_images", "draw_horizon", "CSV_HEADER", "ATTITUDE_HEADER",
           "attitude_path"]

CSV_HEADER = ["file", "column", "row", "confidence"]
ATTITUDE_HEADER = ["file", "roll_deg", "pitch_deg", "residual_px", "method", "quality"]
_WRITE_EVERY_S = 1.0


def attitude_path(out: Path) -> Path:
    """The roll/pitch table written beside ``out``: ``<stem>_attitude.csv``."""
    return out.with_name(f"{out.stem}_attitude.csv")


def draw_horizon(path: Path, image: np.ndarray, skyline, title: str = "", max_width_px: int = 1600) -> Path:
    """The image (scaled to at most ``max_width_px`` wide) with its horizon drawn, as PNG."""
    grey = image
    if grey.ndim == 3:
        grey = cv2.cvtColor(grey[..., :3] if grey.shape[2] == 4 else grey, cv2.COLOR_BGR2GRAY)
    grey = grey.astype(np.float32)
    low, high = np.percentile(grey, [0.5, 99.5])
    grey = np.clip((grey - low) / max(high - low, 1e-9) * 255.0, 0, 255).astype(np.uint8)
    scale = min(1.0, max_width_px / grey.shape[1])
    if scale < 1.0:
        grey = cv2.resize(grey, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    picture = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    points = np.column_stack([(skyline.columns + 0.5) * scale - 0.5, (skyline.rows + 0.5) * scale - 0.5])
    shift = 4  # sub-pixel drawing
    cv2.polylines(picture, [np.round(points * (1 << shift)).astype(np.int32)], False, (0, 0, 255), 1,
                  cv2.LINE_AA, shift)
    if title:
        cv2.putText(picture, title, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 255, 255), 1, cv2.LINE_AA)
    ok, data = cv2.imencode(".png", picture)
    if not ok:  # pragma: no cover - OpenCV always encodes a BGR uint8 image
        raise BadInputError("--plot", f"could not encode {path}")
    atomic_write_bytes(Path(path), data.tobytes())
    return Path(path)


def _read_done(out: Path, header: list[str]) -> tuple[dict[str, list[list[str]]], list[str]]:
    """Rows of an earlier run's table grouped by file (in order), to resume."""
    groups: dict[str, list[list[str]]] = {}
    with out.open(newline="") as stream:
        reader = csv.reader(stream)
        first = next(reader, None)
        if first is None:
            return groups, []
        if [h.strip() for h in first] != header:
            raise BadInputError("--out", f"{out} exists and is not a horizon table (use --force to overwrite)")
        for line, record in enumerate(reader, start=2):
            if len(record) != len(header):
                raise BadInputError("--out", "unreadable row (use --force to start over)", f"{out}:{line}")
            groups.setdefault(record[0], []).append(record)
    return groups, list(groups)


def horizon_images(images, out: Path, *, method: str = "auto", threshold: float | None = None,
                   camera: str | None = None, altitude_m: float | None = None, lat_deg: float = 60.0,
                   yaw_deg: float = 0.0, refraction: float | None = None, plot: Path | None = None,
                   force: bool = False, progress: bool = True) -> dict:
    """Detect the horizon of each image and write the tables; see the command's help.

    Returns a summary: ``out``, ``attitude_out`` (or None), ``images`` (one dict per image
    of this run: file, method, quality, n_columns, and roll_deg, pitch_deg, residual_px with
    a camera), ``failed`` (file, error) and ``resumed`` (images of this run already in ``--out``, skipped).
    """
    from seacam.attitude.skyline import SkylineDetectConfig, detect_skyline
    from seacam.attitude.estimator.sea_horizon import sea_horizon_attitude
    from seacam.geometry import DEFAULT_REFRACTION, Camera, camera_attitude, load_camera
    from seacam.validate import in_range, positive

    images = [Path(p) for p in images]
    if not images:
        raise BadInputError("IMAGES", "give at least one image")
    config = SkylineDetectConfig(method=method, threshold=threshold)
    if (camera is None) != (altitude_m is None):
        raise BadInputError("--camera/--altitude", "give both for roll and pitch, or neither")
    cam = spec = None
    if camera is not None:
        positive("--altitude", altitude_m)
        in_range("--lat-deg", lat_deg, -90.0, 90.0)
        spec = load_camera(camera)
        cam = Camera.from_pose(spec, lat_deg, 0.0, altitude_m, camera_attitude(yaw_deg, 0.0, 0.0),
                               DEFAULT_REFRACTION if refraction is None else refraction)
    out = Path(out)
    att_out = attitude_path(out) if cam is not None else None
    groups: dict[str, list[list[str]]] = {}
    att_groups: dict[str, list[list[str]]] = {}
    if out.exists() and not force:
        groups, _ = _read_done(out, CSV_HEADER)
        if att_out is not None and att_out.exists():
            att_groups, _ = _read_done(att_out, ATTITUDE_HEADER)
        # an image whose attitude row is missing (interrupted between tables) is redone
        if att_out is not None:
            groups = {f: rows for f, rows in groups.items() if f in att_groups}
    todo = [p for p in images if str(p) not in groups]
    resumed = len(images) - len(todo)
    size = (spec.intrinsics.width, spec.intrinsics.height) if spec is not None else None
    results: list[dict] = []
    failed: list[dict] = []

    def flush() -> None:
        atomic_write_text(out, csv_text(CSV_HEADER, [r for rows in groups.values() for r in rows]))
        if att_out is not None:
            atomic_write_text(att_out, csv_text(ATTITUDE_HEADER,
                                                [r for f, rows in att_groups.items() if f in groups for r in rows]))

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    console = Console(stderr=True, soft_wrap=True)
    last_write = time.monotonic()
    try:
        with Progress(TextColumn("horizon"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                      console=console, disable=not progress or len(todo) < 2) as bar:
            task = bar.add_task("horizon", total=len(todo))
            for path in todo:
                try:
                    image = read_image(path, size)
                    start = time.perf_counter()
                    skyline = detect_skyline(image, config, where=str(path))
                    seconds = time.perf_counter() - start
                    result = {"file": str(path), "method": skyline.method, "quality": round(skyline.quality, 4),
                              "n_columns": len(skyline), "seconds": round(seconds, 5)}
                    if cam is not None:
                        try:
                            roll, pitch, residual = sea_horizon_attitude(skyline, cam, yaw_deg)
                        except SeacamError as error:
                            raise BadInputError("image", f"no roll and pitch from its horizon: {error}", str(path)) from None
                        result.update(roll_deg=roll, pitch_deg=pitch, residual_px=residual)
                        att_groups[str(path)] = [[str(path), repr(roll), repr(pitch), repr(residual),
                                                  skyline.method, repr(float(skyline.quality))]]
                    groups[str(path)] = [[str(path), repr(float(c)), repr(float(r)), repr(float(q))]
                                         for c, r, q in zip(skyline.columns, skyline.rows, skyline.confidence)]
                    results.append(result)
                    if plot is not None:
                        text = f"{path.name}: {skyline.method}"
                        if cam is not None:
                            text += f", roll {result['roll_deg']:.3f}, pitch {result['pitch_deg']:.3f} deg"
                        draw_horizon(Path(plot) / f"{path.stem}_horizon.png", image, skyline, text)
                except SeacamError as error:
                    failed.append({"file": str(path), "error": str(error)})
                    console.print(f"seacam: skipped {path}: {error}", markup=False, highlight=False)
                if time.monotonic() - last_write >= _WRITE_EVERY_S:
                    flush()
                    last_write = time.monotonic()
                bar.advance(task)
    finally:
        flush()  # also when interrupted: what is done is kept for the rerun
    atomic_write_text(out.with_name(out.name + ".manifest.json"), dumps_json({
        "command": "seacam attitude horizon", "seacam_version": __version__, "method": method,
        "threshold": threshold, "camera": camera, "altitude_m": altitude_m, "lat_deg": lat_deg,
        "yaw_deg": yaw_deg, "refraction": cam.refraction if cam is not None else None,
        "images": [str(p) for p in images], "failed": failed}) + "\n")
    return {"out": str(out), "attitude_out": None if att_out is None else str(att_out),
            "images": results, "failed": failed, "resumed": resumed}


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
    ) -> None:
        """The skyline / sea horizon in each image; roll and pitch with --camera and --altitude."""
        if threshold is not None and not math.isfinite(threshold):
            raise BadInputError("--threshold", f"must be finite, got {threshold!r}")
        summary = horizon_images(images, out, method=method, threshold=threshold, camera=camera,
                                 altitude_m=altitude, lat_deg=lat_deg, yaw_deg=yaw_deg, refraction=refraction,
                                 plot=plot, force=force)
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
