"""The attitude part's batches: estimate, horizon and calibrate over many images, on the
resumable batch runner (:mod:`seacam.io.batch`), from objects (a CameraSpec, a Dsm, a
position, a refraction coefficient) rather than names.

Order: ``estimate_images`` treats its images as one sequence from one position (thesis
3.4): one chain, each image tracked from the previous image's written row (the first
searches yaw globally unless it is known, an image whose yaw was unobservable makes the
next search globally again). A chain runs one image after the other wherever it runs, so
the rows are the same in-process and on any Dask cluster; what runs in parallel are
independent items (``horizon_images``, the skyline detection of ``calibrate_images``).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from functools import partial
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from seacam import __version__
from seacam.errors import BadInputError, SeacamError
from seacam.geometry import DEFAULT_REFRACTION, Camera, camera_attitude
from seacam.io.batch import BatchOptions, Item, ItemResult, Table, run_batch
from seacam.io.images import read_image
from seacam.io.manifest import Manifest, file_sha256
from seacam.io.tables import csv_text, read_csv_rows

__all__ = ["setup_scene", "load_image", "detect", "estimate_images", "horizon_images", "calibrate_images", "read_sweep",
           "elements_csv", "attitude_path", "skylines_path", "ESTIMATE_HEADER", "HORIZON_HEADER",
           "ATTITUDE_HEADER", "ELEMENTS_HEADER"]

ESTIMATE_HEADER = ["file", "roll_deg", "pitch_deg", "yaw_deg", "residual_px", "n_points", "yaw_observable",
                   "yaw_uniqueness", "mode", "verdict", "verdict_reason", "seconds", "detect_seconds"]
HORIZON_HEADER = ["file", "column", "row", "confidence"]
ATTITUDE_HEADER = ["file", "roll_deg", "pitch_deg", "residual_px", "method", "quality"]
ELEMENTS_HEADER = ["azimuth_deg", "elevation_deg", "distance_m", "height_m", "lat_deg", "lon_deg",
                   "is_sea_horizon"]


# --------------------------------------------------------------------------- shared steps
def setup_scene(dsm, spec, position: tuple[float, float, float], n_lines: int = 2000,
                refraction: float = DEFAULT_REFRACTION):
    """(camera with zero attitude, skyline elements) of ``spec`` at ``position`` = (lat_deg,
    lon_deg, alt_m above the sea) over the Dsm ``dsm``."""
    from seacam.terrain.skyline_elements import SkylineConfig, skyline_elements

    lat, lon, alt = position
    elements = skyline_elements(dsm, lat, lon, alt, SkylineConfig(n_lines=n_lines, refraction=refraction))
    camera = Camera.from_pose(spec, lat, lon, alt, camera_attitude(0.0, 0.0, 0.0), refraction)
    return camera, elements


def load_image(path: Path, spec) -> np.ndarray:
    """An image as stored (grey or BGR, 8 or 16 bit); BadInputError if unreadable or of the
    wrong size for the camera ``spec``."""
    return read_image(path, (spec.intrinsics.width, spec.intrinsics.height))


def detect(image: np.ndarray, method: str, where: str):
    """The skyline in an image (seacam.attitude.skyline)."""
    from seacam.attitude.skyline import SkylineDetectConfig, detect_skyline

    return detect_skyline(image, SkylineDetectConfig(method=method), where=where)


def elements_csv(elements) -> str:
    """CSV text of skyline elements, one row per azimuth (columns ``ELEMENTS_HEADER``)."""
    rows = zip(np.degrees(elements.azimuth_rad), np.degrees(elements.elevation_rad),
               elements.ground_distance_m, elements.height_m, elements.element_lat_deg,
               elements.element_lon_deg, elements.is_sea_horizon.astype(int))
    return csv_text(ELEMENTS_HEADER, rows)


def _camera_settings(spec) -> dict[str, Any]:
    """What of a camera spec makes results: its name and its lens (a changed TOML of the
    same name is another camera)."""
    return {"--camera": spec.name, "camera_intrinsics": asdict(spec.intrinsics),
            "camera_distortion": asdict(spec.distortion)}


def _dsm_settings(dsm) -> dict[str, Any]:
    return {"--dsm": dsm.source, "dsm_grid": {"shape": list(dsm.shape), "cell_m": dsm.cell_size_m,
                                              "crs": dsm.crs.to_string()}, "--dsm-surface": dsm.surface}


_SCENE_FLAGS = {"camera_intrinsics": "--camera", "camera_distortion": "--camera", "dsm_grid": "--dsm"}


# ------------------------------------------------------------------------------- frames
#: The most frames one batch works through (as many as seacam.io.frames.collect_frames takes).
MAX_FRAMES = 1_000_000


def as_frames(images) -> list:
    """``seacam.io.frames.Frame`` objects of ``images``: Frames as they are; a path stands
    for what :func:`seacam.io.frames.collect_frames` makes of it (a folder's images, a
    video's frames, an image), except that an image file it refuses (unreadable, truncated)
    stays one frame that fails when it is loaded, so that the batch reports and skips it."""
    from seacam.io.frames import Frame, collect_frames

    frames = []
    for image in images:
        if isinstance(image, Frame):
            frames.append(image)
            continue
        path = Path(image)
        try:
            frames += collect_frames([path], max_frames=max(1, MAX_FRAMES - len(frames)), field="IMAGES")
        except BadInputError:
            if not path.is_file():
                raise
            frames.append(Frame(path.name, None, path, partial(_checked_image, path)))
    return frames


def _checked_image(path: Path) -> np.ndarray:
    """An image file, checked (:func:`seacam.io.frames.check_image_file`) and read."""
    from seacam.io.frames import check_image_file

    check_image_file(path)
    return read_image(path)


def frame_key(frame) -> str:
    """A frame's name in the result tables: its file's path, ``<video path>#<index>`` for a
    video's frame."""
    return str(Path(frame.path).with_name(frame.name))


def frame_poses(frames, position=None, poses=None, time_offset_s: float = 0.0) -> list:
    """Each frame's pose: ``position`` (lat_deg, lon_deg, alt_m) for all, or the Pose of the
    PoseTable ``poses`` for the frame (:meth:`PoseTable.for_frame`, its time shifted by
    ``time_offset_s``), or the BadInputError saying why the table has none (that frame is
    then reported and skipped by the batch)."""
    if (position is None) == (poses is None):
        raise BadInputError("--position/--poses", "give the camera's position or a pose table")
    if poses is None:
        return [tuple(float(v) for v in position)] * len(frames)
    looked_up = []
    for frame in frames:
        try:
            looked_up.append(poses.for_frame(frame.name, frame.time_s, time_offset_s))
        except BadInputError as error:
            problem = error.problem if frame.name in error.problem else f"frame {frame.name}: {error.problem}"
            looked_up.append(BadInputError(error.field, problem, error.where))
    return looked_up


def camera_position(spec, pose, refraction: float = DEFAULT_REFRACTION) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_m) of the camera centre of ``pose`` (a Pose, lever arm
    included, or already such a tuple)."""
    if isinstance(pose, tuple):
        return pose
    from seacam.geometry.poses import camera_from_pose

    camera = camera_from_pose(spec, pose, refraction)
    lat, lon, alt = camera.frame.ned_to_geodetic(camera.position_ned.reshape(1, 3))
    return float(np.ravel(lat)[0]), float(np.ravel(lon)[0]), float(np.ravel(alt)[0])


def _pose_settings(position, poses, time_offset_s: float) -> dict[str, Any]:
    if poses is None:
        return {"--position": list(position)}
    source = Path(poses.source)
    content = file_sha256(source, "--poses/--ulog") if source.is_file() else None
    return {"pose_source": poses.source, "pose_source_sha256": content, "--time-s": time_offset_s}


# ------------------------------------------------------------------------------- estimate
@dataclass(frozen=True)
class _EstimateContext:
    scenes: dict  # (lat_deg, lon_deg, alt_m) -> (camera, elements, estimator)
    spec: Any
    method: str
    yaw_deg: float | None
    init_roll_deg: float
    init_pitch_deg: float
    plot: Path | None


def _guess(context: _EstimateContext, previous):
    """Where an image's search starts: the given start, or the previous image's written row
    (an attitude in its local NED, still the start where the next frame's position moved:
    the local frames of positions a flight apart differ by far less than the search's reach)."""
    from seacam.attitude.estimator.types import AttitudeGuess

    known = context.yaw_deg is not None
    if previous is None:
        return AttitudeGuess(context.init_roll_deg, context.init_pitch_deg, context.yaw_deg, yaw_known=known)
    row = dict(zip(ESTIMATE_HEADER, previous[0][0]))
    roll, pitch = float(row["roll_deg"]), float(row["pitch_deg"])
    if known:
        return AttitudeGuess(roll, pitch, context.yaw_deg, yaw_known=True)
    yaw = float(row["yaw_deg"]) if row["yaw_observable"] == "true" and row["yaw_deg"] else None
    return AttitudeGuess(roll, pitch, yaw)


def _estimate_item(context: _EstimateContext, payload, previous) -> ItemResult:
    """One frame of an estimate batch: detect (or read) its skyline, estimate from the
    skyline elements of its position, plot."""
    from seacam.attitude.estimator.estimate import synthetic_skyline
    from seacam.attitude.plots import write_skyline_plot

    key, frame, skyline, position = payload
    if isinstance(position, BadInputError):
        raise position
    camera, elements, estimator = context.scenes[position]
    spec = context.spec
    size = (spec.intrinsics.width, spec.intrinsics.height)
    image = None
    start = time.perf_counter()
    if skyline is not None:
        from seacam.attitude.skyline import read_skyline_csv

        detected = read_skyline_csv(skyline, size)
    else:
        image = _sized(frame, size)
        detected = detect(image, context.method, key)
    detect_seconds = time.perf_counter() - start
    try:
        result = estimator.estimate(detected, _guess(context, previous))
    except BadInputError as error:
        raise BadInputError(error.field, error.problem, key) from None
    if not result.ok:
        # a rejected estimate is a failed frame, never a row (nor the next frame's guess)
        raise BadInputError("image", f"attitude rejected: {result.verdict_reason} (residual "
                            f"{result.residual_px:.2f} px over {result.n_points} points)", key)
    row = {"file": key, **result.as_row(), "mode": result.mode, "detect_seconds": round(detect_seconds, 5)}
    if context.plot is not None:
        if image is None:
            image = _sized(frame, size)
        pixels = synthetic_skyline(elements, camera.with_attitude(result.ned_from_camera))
        yaw_text = f"{result.yaw_deg:.3f}" if result.yaw_observable else "unobservable"
        write_skyline_plot(Path(context.plot) / f"{_stem(frame)}_skyline.png", image, detected, pixels,
                           f"{frame.name}: roll {result.roll_deg:.3f}, pitch {result.pitch_deg:.3f}, "
                           f"yaw {yaw_text} deg; residual {result.residual_px:.2f} px")
    cells = [row["file"], row["roll_deg"], row["pitch_deg"], row["yaw_deg"], row["residual_px"], row["n_points"],
             "true" if row["yaw_observable"] else "false", row["yaw_uniqueness"], row["mode"], row["verdict"],
             row["verdict_reason"], row["seconds"], row["detect_seconds"]]
    return ItemResult(([cells],), row)


def _sized(frame, size: tuple[int, int] | None) -> np.ndarray:
    """A frame's image, checked to be ``size`` (width, height) px where given."""
    image = frame.load()
    if size is not None and (image.shape[1], image.shape[0]) != tuple(size):
        raise BadInputError("image", f"is {image.shape[1]} x {image.shape[0]} px, the camera is "
                            f"{size[0]} x {size[1]} px", frame_key(frame))
    return image


def _stem(frame) -> str:
    """A file-name stem for a frame's pictures (``clip_3`` for ``clip.avi#3``)."""
    stem, _, index = frame.name.partition("#")
    return Path(stem).stem + (f"_{index}" if index else "")


def estimate_images(images: Sequence, dsm, spec, position: tuple[float, float, float] | None, out: Path, *,
                    poses=None, time_offset_s: float = 0.0,
                    init_roll_deg: float = 0.0, init_pitch_deg: float = 0.0, yaw_deg: float | None = None,
                    skylines: Sequence[Path] | None = None, n_lines: int = 2000,
                    refraction: float = DEFAULT_REFRACTION, plot: Path | None = None, method: str = "auto",
                    config=None, options: BatchOptions = BatchOptions(label="estimate")) -> dict:
    """Camera attitude of a sequence of frames (thesis ch. 3), one row per frame in ``out``
    (columns ``ESTIMATE_HEADER``), resumable; see the module docstring.

    ``images``: Frames (``seacam.io.frames.collect_frames``) or image paths. Their position:
    ``position`` (lat_deg, lon_deg, alt_m) for all, or ``poses`` (a PoseTable, looked up per
    frame, see :func:`frame_poses`); the skyline elements are drawn once per distinct
    position. ``skylines``: one skyline CSV per frame instead of detecting it. Returns
    ``out``, ``rows`` (one dict per frame that is done, this run's or resumed, in order),
    ``failed`` (file, error) and ``resumed`` (how many were done before).
    """
    from seacam.attitude.estimator.estimate import AttitudeEstimator
    from seacam.attitude.estimator.types import EstimateConfig

    frames = as_frames(images)
    if not frames:
        raise BadInputError("IMAGES", "give at least one image")
    if skylines and len(skylines) != len(frames):
        raise BadInputError("--skyline", f"give one per image: {len(skylines)} for {len(frames)} images")
    if yaw_deg is not None and not math.isfinite(yaw_deg):
        raise BadInputError("--yaw-deg", f"must be finite, got {yaw_deg!r}")
    config = config or EstimateConfig()
    where = [p if isinstance(p, BadInputError) else camera_position(spec, p, refraction)
             for p in frame_poses(frames, position, poses, time_offset_s)]
    scenes = {}
    for spot in where:
        if not isinstance(spot, BadInputError) and spot not in scenes:
            camera, elements = setup_scene(dsm, spec, spot, n_lines, refraction)
            scenes[spot] = (camera, elements, AttitudeEstimator(elements, camera, config))
    context = _EstimateContext(scenes, spec, method, yaw_deg, init_roll_deg, init_pitch_deg,
                               None if plot is None else Path(plot))
    settings = {**_dsm_settings(dsm), **_camera_settings(spec), **_pose_settings(position, poses, time_offset_s),
                "--n-lines": n_lines, "--refraction": refraction, "--method": method,
                "--init-roll-deg": init_roll_deg, "--init-pitch-deg": init_pitch_deg, "--yaw-deg": yaw_deg,
                "--skyline": [str(p) for p in skylines] if skylines else None, **asdict(config)}
    flags = {**_SCENE_FLAGS, "dsm_sigma_cells": "--equal-weights", "dsm_roughness_factor": "--equal-weights",
             "max_residual_px": "--max-residual-px", "doubtful_residual_px": "--max-residual-px",
             "pose_source": "--poses/--ulog", "pose_source_sha256": "--poses/--ulog"}
    items = [Item(frame_key(f), (frame_key(f), f, str(skylines[i]) if skylines else None, where[i]),
                  chain="sequence") for i, f in enumerate(frames)]
    result = run_batch(items, _estimate_item, context, [Table(Path(out), ESTIMATE_HEADER)],
                       Manifest("seacam attitude estimate", settings, flags=flags), options)
    return {"out": str(out), "rows": list(result.info.values()), "failed": result.failed,
            "resumed": result.resumed}


# -------------------------------------------------------------------------------- horizon
def _beside(out: Path, tail: str) -> Path:
    """``<stem of out><tail>`` in the folder of ``out``."""
    return Path(out).with_name(f"{Path(out).stem}{tail}")


def attitude_path(out: Path) -> Path:
    """The roll/pitch table written beside ``out``: ``<stem>_attitude.csv``."""
    return _beside(out, "_attitude.csv")


def _skyline_rows(name: str, skyline) -> list[list]:
    """A detected skyline as table rows (``HORIZON_HEADER``: file, column, row, confidence)."""
    return [[name, float(c), float(r), float(q)] for c, r, q in zip(skyline.columns, skyline.rows,
                                                                    skyline.confidence)]


@dataclass(frozen=True)
class _HorizonContext:
    config: Any
    size: tuple[int, int] | None
    plot: Path | None
    limits_deg: tuple[float, float] | None = None  # (pitch, roll) ranges of the band prior


def _horizon_item(context: _HorizonContext, payload, previous) -> ItemResult:
    """One frame of a horizon batch: its horizon rows (and roll, pitch with a camera)."""
    from seacam.attitude.estimator.sea_horizon import sea_horizon_attitude
    from seacam.attitude.plots import draw_horizon
    from seacam.attitude.skyline import detect_skyline

    key, frame, camera, yaw_deg = payload
    if isinstance(camera, BadInputError):
        raise camera
    image = _sized(frame, context.size)
    start = time.perf_counter()
    band = None
    if context.limits_deg is not None:
        from seacam.attitude.estimator.sea_horizon import horizon_band_rows

        band = horizon_band_rows(camera, *context.limits_deg)
    skyline = detect_skyline(image, context.config, where=key, band=band)
    seconds = time.perf_counter() - start
    info = {"file": key, "method": skyline.method, "quality": round(skyline.quality, 4),
            "n_columns": len(skyline), "seconds": round(seconds, 5)}
    rows = (_skyline_rows(key, skyline),)
    if camera is not None:
        try:
            roll, pitch, residual = sea_horizon_attitude(skyline, camera, yaw_deg)
        except SeacamError as error:
            raise BadInputError("image", f"no roll and pitch from its horizon: {error}", key) from None
        info.update(roll_deg=roll, pitch_deg=pitch, residual_px=residual)
        rows += ([[key, roll, pitch, residual, skyline.method, float(skyline.quality)]],)
    if context.plot is not None:
        text = f"{frame.name}: {skyline.method}"
        if camera is not None:
            text += f", roll {info['roll_deg']:.3f}, pitch {info['pitch_deg']:.3f} deg"
        draw_horizon(Path(context.plot) / f"{_stem(frame)}_horizon.png", image, skyline, text)
    return ItemResult(rows, info)


def _horizon_cameras(frames, spec, altitude_m, lat_deg, yaw_deg, refraction, poses, time_offset_s) -> list:
    """(camera or BadInputError or None, yaw_deg) per frame: no camera without ``spec``; the
    one camera at ``altitude_m`` above the sea at ``lat_deg``, turned to ``yaw_deg``; or each
    frame's camera of the PoseTable ``poses`` (its altitude sets the dip, its yaw is held, its
    roll and pitch start the fit)."""
    from seacam.validate import in_range, positive

    if spec is None:
        if altitude_m is not None or poses is not None:
            raise BadInputError("--camera", "give it with --altitude-m or --poses for roll and pitch")
        return [(None, yaw_deg)] * len(frames)
    if poses is None:
        if altitude_m is None:
            raise BadInputError("--altitude-m", "give it (or --position or --poses) with --camera for roll and pitch")
        positive("--altitude-m", altitude_m)
        in_range("--lat-deg", lat_deg, -90.0, 90.0)
        camera = Camera.from_pose(spec, lat_deg, 0.0, altitude_m, camera_attitude(yaw_deg, 0.0, 0.0), refraction)
        return [(camera, yaw_deg)] * len(frames)
    if altitude_m is not None:
        raise BadInputError("--altitude-m", "the altitude comes from --poses: leave it out")
    from seacam.geometry.poses import camera_from_pose

    cameras = []
    for pose in frame_poses(frames, poses=poses, time_offset_s=time_offset_s):
        if isinstance(pose, BadInputError):
            cameras.append((pose, yaw_deg))
            continue
        camera = camera_from_pose(spec, pose, refraction)
        cameras.append((camera, camera.attitude_deg[0]))
    return cameras


def horizon_images(images: Sequence, out: Path, *, method: str = "auto", threshold: float | None = None,
                   spec=None, altitude_m: float | None = None, lat_deg: float = 60.0, yaw_deg: float = 0.0,
                   refraction: float = DEFAULT_REFRACTION, plot: Path | None = None, poses=None,
                   time_offset_s: float = 0.0, pitch_range_deg: float | None = None,
                   roll_range_deg: float | None = None,
                   options: BatchOptions = BatchOptions(label="horizon")) -> dict:
    """The horizon of each frame, one row per column in ``out`` (``HORIZON_HEADER``); with a
    camera ``spec`` and ``altitude_m`` (or a PoseTable ``poses`` giving each frame's
    altitude and yaw, see :func:`frame_poses`) also each frame's roll and pitch from its
    (sea) horizon in :func:`attitude_path` (``ATTITUDE_HEADER``). Independent items,
    resumable; a frame the table has no pose for is reported and skipped.

    ``pitch_range_deg`` / ``roll_range_deg`` (either or both; the other is then the sea
    method's whole range): the camera's pitch and roll lie within that of the frame's
    nominal attitude (level, or the pose's), so the sea horizon is sought only in the band
    that those attitudes and the altitude's dip allow
    (:func:`seacam.attitude.estimator.sea_horizon.horizon_band_rows`). Needs the camera.

    Returns ``out``, ``attitude_out`` (or None), ``images`` (one dict per frame of this
    batch that is done: file, method, quality, n_columns, seconds, and roll_deg, pitch_deg,
    residual_px with a camera), ``failed`` (file, error) and ``resumed``.
    """
    from seacam.attitude.skyline import SkylineDetectConfig

    frames = as_frames(images)
    if not frames:
        raise BadInputError("IMAGES", "give at least one image")
    config = SkylineDetectConfig(method=method, threshold=threshold)
    limits = None
    if pitch_range_deg is not None or roll_range_deg is not None:
        from seacam.validate import in_range

        if spec is None:
            raise BadInputError("--pitch-range-deg" if pitch_range_deg is not None else "--roll-range-deg",
                                "needs --camera and the camera's height (--altitude-m, --position or --poses)")
        whole = {"--pitch-range-deg": 45.0, "--roll-range-deg": config.max_roll_deg}
        limits = tuple(whole[flag] if value is None else in_range(flag, value, 0.0, 45.0, open_low=True)
                       for flag, value in (("--pitch-range-deg", pitch_range_deg),
                                           ("--roll-range-deg", roll_range_deg)))
    cameras = _horizon_cameras(frames, spec, altitude_m, lat_deg, yaw_deg, refraction, poses, time_offset_s)
    out = Path(out)
    tables = [Table(out, HORIZON_HEADER)]
    if spec is not None:
        tables.append(Table(attitude_path(out), ATTITUDE_HEADER))
    size = (spec.intrinsics.width, spec.intrinsics.height) if spec is not None else None
    settings = {"--method": method, "--threshold": threshold,
                **(_camera_settings(spec) if spec is not None else {"--camera": None}),
                "--altitude-m": altitude_m, "--lat-deg": lat_deg, "--yaw-deg": yaw_deg,
                "--refraction": refraction if spec is not None else None,
                "--pitch-range-deg": pitch_range_deg, "--roll-range-deg": roll_range_deg}
    if poses is not None:
        settings.update(_pose_settings(None, poses, time_offset_s))
    context = _HorizonContext(config, size, None if plot is None else Path(plot), limits)
    items = [Item(frame_key(f), (frame_key(f), f, *cameras[i])) for i, f in enumerate(frames)]
    result = run_batch(items, _horizon_item, context, tables,
                       Manifest("seacam attitude horizon", settings, flags={**_SCENE_FLAGS, "pose_source": "--poses/--ulog", "pose_source_sha256": "--poses/--ulog"}),
                       options)
    return {"out": str(out), "attitude_out": None if spec is None else str(attitude_path(out)),
            "images": [result.info[name] for name in result.new], "failed": result.failed,
            "resumed": result.resumed}


# ------------------------------------------------------------------------------ calibrate
def skylines_path(out: Path) -> Path:
    """The detected skylines of a calibration beside its camera TOML: ``<stem>_skylines.csv``."""
    return _beside(out, "_skylines.csv")


@dataclass(frozen=True)
class _DetectContext:
    spec: Any
    method: str


def _skyline_item(context: _DetectContext, payload, previous) -> ItemResult:
    """One image's detected skyline as rows (file, column, row, confidence)."""
    skyline = detect(load_image(Path(payload), context.spec), context.method, payload)
    return ItemResult((_skyline_rows(payload, skyline),), {"method": skyline.method, "quality": float(skyline.quality)})


def read_sweep(path: Path) -> dict[str, tuple[float, float]]:
    """The sweep CSV: ``file, pan_deg, tilt_deg`` per image -> {file: (pan, tilt)}."""
    path = Path(path)
    if not path.is_file():
        raise BadInputError("--sweep", "file not found", str(path))
    rows = read_csv_rows(path, ["pan_deg", "tilt_deg"], text=("file",))
    return {row["file"]: (row["pan_deg"], row["tilt_deg"]) for row in rows}


def calibrate_images(images: Sequence[Path], dsm, spec, position: tuple[float, float, float],
                     sweep: dict[str, tuple[float, float]], skylines_out: Path, *, fit_k1: bool = False,
                     n_lines: int = 2000, refraction: float = DEFAULT_REFRACTION, method: str = "auto",
                     options: BatchOptions = BatchOptions(label="skylines")) -> tuple[dict, str]:
    """Fit fx, fy (and k1) and the mount rotation to a pan-tilt sweep (thesis 3.3.3).

    ``sweep``: {file or file name: (pan_deg, tilt_deg)}. Each image's skyline is detected
    on the batch runner into ``skylines_out`` (resumable), then all are fitted at once.
    Returns (report, calibrated camera TOML text).
    """
    from seacam.attitude.calibration import CalibrationConfig, calibrate_sweep
    from seacam.attitude.skyline import DetectedSkyline

    images = [Path(p) for p in images]
    if len(images) < 2:
        raise BadInputError("IMAGES", f"give at least 2 images of the sweep, got {len(images)}")
    angles = {}
    for image in images:
        key = next((k for k in (str(image), image.name) if k in sweep), None)
        if key is None:
            raise BadInputError("--sweep", f"has no row for image {image.name!r}")
        angles[str(image)] = sweep[key]
    camera, elements = setup_scene(dsm, spec, position, n_lines, refraction)
    settings = {"--method": method, **_camera_settings(spec)}
    detected = run_batch([Item(str(p), str(p)) for p in images], _skyline_item, _DetectContext(spec, method),
                         [Table(Path(skylines_out), HORIZON_HEADER)],
                         Manifest("seacam attitude calibrate", settings, flags=_SCENE_FLAGS), options)
    used = [name for name in detected.rows]
    if len(used) < 2:
        raise BadInputError("IMAGES", f"fewer than 2 images with a skyline ({len(detected.failed)} failed)")
    skylines = []
    for name in used:
        values = np.array([[float(v) for v in row[1:]] for row in detected.rows[name][0]])
        info = detected.info[name]
        skylines.append(DetectedSkyline(values[:, 0], values[:, 1], values[:, 2], info["method"], info["quality"]))
    result = calibrate_sweep(skylines, [angles[n][0] for n in used], [angles[n][1] for n in used], elements, camera,
                             CalibrationConfig(fit_k1=fit_k1))
    yaw, pitch, roll = result.mount_deg
    report = {
        "command": "seacam attitude calibrate", "seacam_version": __version__, "camera": spec.name, "dsm": dsm.source,
        "position": list(position), "skylines": str(skylines_out),
        "fx_px": result.intrinsics.fx, "fy_px": result.intrinsics.fy,
        "cx_px": result.intrinsics.cx, "cy_px": result.intrinsics.cy,
        "k1": result.distortion.k1 if fit_k1 else None,
        "start_fx_px": spec.intrinsics.fx, "start_fy_px": spec.intrinsics.fy,
        "mount_yaw_deg": yaw, "mount_pitch_deg": pitch, "mount_roll_deg": roll,
        "residual_px": result.residual_px, "rms_px": result.rms_px,
        "initial_residual_px": result.initial_residual_px, "n_points": result.n_points,
        "n_images": len(used),
        "images": [{"file": n, "pan_deg": angles[n][0], "tilt_deg": angles[n][1], "residual_px": float(r)}
                   for n, r in zip(used, result.per_image_residual_px)],
        "failed": detected.failed,
    }
    return report, result.camera_toml(f"{spec.name} (calibrated)")
