"""``seacam thermal``: find, locate, classify and track objects at sea in thermal frames
(thesis chapter 6): detect, chips, train, evaluate, run."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import List, Optional

import typer

from seacam.cli.options import (camera_option, force_option, json_option, load_camera_option, number_option,
                                out_dir_option, parse_numbers, seed_option)
from seacam.errors import BadInputError

__all__ = ["app"]

app = typer.Typer(help="Thermal search and rescue: detect, chips, train, evaluate, run (thesis ch. 6).",
                  no_args_is_help=True)

FRAMES_HELP = "Thermal frames: 16- or 8-bit images, folders of them (name order) or videos."
POSES_HELP = "Per-frame pose table CSV (file, time_s, lat_deg, lon_deg, alt_m, roll_deg, pitch_deg, yaw_deg)."
RANGE_HELP = ("LOW,HIGH counts mapped to 0 and 255 (skips the streaming pass over all frames that finds the "
              "dataset-wide range, thesis 6.2).")


def _method_option():
    return typer.Option("mog", "--method", help="Background model: mog (bgsegm MOG) or mog2.")


def _range_option():
    return typer.Option(None, "--range-counts", help=RANGE_HELP, metavar="LOW,HIGH")


def _clip_option():
    return number_option(1e-4, "--clip-fraction", "Fraction of pixels clipped at each end by the dataset-wide "
                         "16->8 bit mapping (0: thesis min/max).", 0.0, 0.49)


def _model_scale_option():
    return typer.Option(None, "--model-scale", help="The mixture models blocks of N x N pixels, each block's most "
                        "extreme pixel (2: a quarter of the time; 1: every pixel, the plain detector); 1 or 2 "
                        "[default: the detector's, 2].", callback=_check_model_scale, metavar="1|2")


def _check_model_scale(value: Optional[int]) -> Optional[int]:
    if value is not None and value not in (1, 2):
        raise BadInputError("--model-scale", f"must be 1 or 2, got {value}")
    return value


def _annotate_option():
    return typer.Option(True, "--annotate/--no-annotate", help="Write annotated frames.")


def _print_json(value) -> None:
    from seacam.io import dumps_json

    print(dumps_json(value))


def _frames_and_poses(frames: List[Path], poses: Path, camera: str):
    from seacam.io.frames import collect_frames
    from seacam.io.poses import read_pose_table

    spec = load_camera_option(camera)
    found = collect_frames(frames, field="FRAMES")
    try:
        table = read_pose_table(poses)
    except BadInputError as error:
        raise BadInputError("--poses", f"{error.field}: {error.problem}", error.where or str(poses)) from None
    return found, table, spec


def _normalisation(frames, range_counts: Optional[str], clip_fraction: float):
    from seacam.errors import SeacamError
    from seacam.thermal.frames import Normalisation, load_thermal, normalisation_of

    if range_counts is not None:
        low, high = parse_numbers("--range-counts", range_counts, 2)
        if not high > low:
            raise BadInputError("--range-counts", "HIGH must exceed LOW")
        return Normalisation(low, high)

    def readable():
        for frame in frames:
            try:
                yield load_thermal(frame)
            except SeacamError:
                continue  # reported when the frame is processed

    return normalisation_of(readable(), clip_fraction)


def _pipeline_config(method: str, person_alert: float, chunk_frames: int, annotate: bool,
                     model_scale: Optional[int] = None):
    """The pipeline's settings; ``model_scale`` None keeps DetectorConfig's."""
    from dataclasses import replace

    from seacam.thermal.detect import DetectorConfig
    from seacam.thermal.pipeline import PipelineConfig

    detector = DetectorConfig(method=method)
    if model_scale is not None:
        detector = replace(detector, model_scale=model_scale)
    return PipelineConfig(detector=detector, person_alert=person_alert,
                          chunk_frames=chunk_frames, annotate=annotate)


def _check_out(out: Path, names, force: bool) -> Path:
    from seacam.io.atomic import check_writable_folder

    return check_writable_folder(out, names, force)


@app.command("detect")
def detect_command(
    frames: List[Path] = typer.Argument(..., help=FRAMES_HELP),
    poses: Path = typer.Option(..., "--poses", help=POSES_HELP),
    camera: str = camera_option(),
    out: Path = out_dir_option("Folder for detections.csv, annotated/ and the manifest.", required=True),
    method: str = _method_option(),
    model_scale: Optional[int] = _model_scale_option(),
    range_counts: Optional[str] = _range_option(),
    clip_fraction: float = _clip_option(),
    annotate: bool = _annotate_option(),
    force: bool = force_option(),
    json_out: bool = json_option(),
) -> None:
    """Find objects on the sea in thermal frames (GMM background model) and locate them."""
    from seacam.thermal.pipeline import run_stream

    found, table, spec = _frames_and_poses(frames, poses, camera)
    _check_out(out, ["detections.csv"], force)
    norm = _normalisation(found, range_counts, clip_fraction)
    config = _pipeline_config(method, 0.2, 200, annotate, model_scale)
    summary = run_stream(found, table, spec, norm, config, out, None, force,
                         settings={"camera": camera, "poses": str(poses), "method": method,
                                   "model_scale": config.detector.model_scale})
    _report(summary, out, json_out)


def _report(summary: dict, out: Path, json_out: bool) -> None:
    from seacam.io import atomic_write_text, dumps_json

    atomic_write_text(out / "summary.json", dumps_json(summary))
    if json_out:
        _print_json(summary)
        return
    fps = summary.get("frames_per_second")
    line = (f"{out}: {summary['frames']} frames ({summary['frames_skipped']} skipped), "
            f"{summary['detections']} detections, {fps:.1f} frames/s" if fps else f"{out}: no frames")
    if "tracks" in summary:
        line += f"; {summary['tracks']} tracks, {summary['alerts']} possible-person alerts"
    print(line)


@app.command("chips")
def chips_command(
    frames: Optional[List[Path]] = typer.Argument(None, help=FRAMES_HELP + " (or give --coco and --images)."),
    poses: Path = typer.Option(..., "--poses", help=POSES_HELP + " For --coco: one row per image."),
    camera: str = camera_option(),
    out: Path = out_dir_option("Dataset folder to write (chips8/, chips16/, labels.csv, dataset.json).",
                               required=True),
    coco: Optional[Path] = typer.Option(None, "--coco", help="COCO-style box annotations (JSON).", dir_okay=False),
    images: Optional[Path] = typer.Option(None, "--images", help="Folder of the --coco file's images.",
                                          file_okay=False),
    largest_object_m: float = number_option(9.0, "--largest-object-m", "Largest object expected, metres "
                                            "(sets the chip's ground size, thesis 6.5).", 0.1, 500.0, open_low=True),
    margin_m: float = number_option(1.0, "--margin-m", "Margin around it on each side, metres.", 0.0, 100.0),
    input_px: str = typer.Option("32", "--input-px", help="Chip side after resampling, pixels (8-256), or auto: "
                                 "the side at which a chip's pixel is the median object's (--coco) or frame "
                                 "centre's ground pixel, so the camera's resolution is kept "
                                 "(seacam.thermal.chips.resolving_input_px; clamped into 8-256)."),
    range_counts: Optional[str] = _range_option(),
    clip_fraction: float = _clip_option(),
    force: bool = force_option(),
    json_out: bool = json_option(),
) -> None:
    """Cut chips into a dataset folder: from frames (detected, auto-labelled by area) or
    from COCO boxes with a per-image pose table."""
    from dataclasses import replace

    from seacam.thermal.chips import ChipConfig, chip_meta, write_dataset

    side_px = _input_px(input_px)
    chips = ChipConfig(largest_object_m, margin_m, side_px or 32)
    _check_out(out, ["labels.csv", "dataset.json"], force)
    if coco is not None or images is not None:
        if coco is None or images is None or frames:
            raise BadInputError("--coco", "give --coco and --images together, and no FRAMES")
        from seacam.io.poses import read_pose_table
        from seacam.thermal.importer import coco_ground_pixels_m, import_coco

        spec = load_camera_option(camera)
        table = read_pose_table(poses)
        if side_px is None:
            chips = _resolving(chips, coco_ground_pixels_m(coco, images, table, spec), "--coco boxes")
        rows, chips8, classes = import_coco(coco, images, table, spec, chips)
        write_dataset(out, rows, chips8, None, chip_meta(chips, classes, f"coco:{coco}"))
        summary = {"chips": len(rows), "labels": {c: sum(r["label"] == c for r in rows) for c in classes}}
    else:
        if not frames:
            raise BadInputError("FRAMES", "give frames, or --coco and --images")
        from seacam.thermal.pipeline import dataset_from_frames

        found, table, spec = _frames_and_poses(frames, poses, camera)
        if side_px is None:
            chips = _resolving(chips, _centre_pixels_m(table, spec), "frame centres (--poses)")
        config = replace(_pipeline_config("mog", 0.2, 200, False), chips=chips)
        summary = dataset_from_frames(found, table, spec, _normalisation(found, range_counts, clip_fraction),
                                      config, out, "frames")
    if json_out:
        _print_json(summary)
    else:
        print(f"{out}: {summary['chips']} chips " + ", ".join(f"{k} {v}" for k, v in summary["labels"].items()))


def _input_px(value: str) -> Optional[int]:
    """``--input-px``: a side in [8, 256] pixels, or None for auto."""
    if value.strip().lower() == "auto":
        return None
    try:
        side = int(value)
    except ValueError:
        raise BadInputError("--input-px", f"must be a whole number of pixels or auto, got {value!r}") from None
    if not 8 <= side <= 256:
        raise BadInputError("--input-px", f"must be in [8, 256] or auto, got {side}")
    return side


def _resolving(chips, pixels_m, where: str):
    """``chips`` with the side at which a chip's pixel is the median ground pixel."""
    from dataclasses import replace

    import numpy as np

    from seacam.thermal.chips import resolving_input_px

    pixels_m = [p for p in pixels_m if p > 0]
    if not pixels_m:
        raise BadInputError("--input-px", f"auto needs objects or frames whose centre sees the ground ({where})")
    side = resolving_input_px(chips, float(np.median(pixels_m)))
    return replace(chips, input_px=int(min(256, max(8, side))))


def _centre_pixels_m(table, spec) -> list:
    """The ground size (m) of each pose's image-centre pixel; poses looking above the
    horizon there are left out."""
    import numpy as np

    from seacam.geometry.poses import camera_from_pose
    from seacam.thermal.objects import object_geometry

    centre = np.array([[(spec.intrinsics.width - 1) / 2.0, (spec.intrinsics.height - 1) / 2.0]])
    pixels = []
    for pose in table.poses:
        geometry = object_geometry(camera_from_pose(spec, pose), centre)
        if geometry is not None:
            pixels.append(geometry.pixel_m)
    return pixels


@app.command("train")
def train_command(
    dataset: Path = typer.Argument(..., help="Dataset folder (seacam thermal chips)."),
    out: Path = out_dir_option("Model folder to write (model.pt, model.json, model.onnx, cv.json).", required=True),
    folds: Optional[int] = number_option(None, "--folds", "k-fold cross-validation first (thesis: 5).", 2, 20),
    runs: int = number_option(1, "--runs", "Repetitions of the cross-validation (thesis: 10).", 1, 100),
    no_area: bool = typer.Option(False, "--no-area", help="Leave the observed area out of the network."),
    bits: int = number_option(8, "--bits", "Chips of 8 or 16 bit.", 8, 16),
    dropout: float = number_option(0.5, "--dropout", "Dropout probability (thesis: 0.2 or 0.5).", 0.0, 0.9),
    patience: int = number_option(50, "--patience", "Epochs without a better validation loss before "
                                  "stopping.", 1, 10_000),
    max_epochs: int = number_option(500, "--max-epochs", "Most epochs.", 1, 100_000),
    chip_scale: str = typer.Option("dataset", "--chip-scale", help="Each chip divided by the training set's "
                                   "spread (dataset) or by its own peak contrast (chip: the shape counts, not "
                                   "how warm the object was)."),
    jitter: bool = typer.Option(False, "--jitter/--no-jitter", help="Augment with a small random scale, shift, "
                                "contrast and observed area besides the flips and quarter turns."),
    average_views: bool = typer.Option(False, "--average-views/--one-view", help="Average each chip's logits "
                                       "over its eight flips and quarter turns (eight network passes a chip)."),
    class_weight: str = typer.Option("none", "--class-weight", help="none, or balanced: each class's loss "
                                     "weighted by the inverse of its share."),
    lr_patience: int = number_option(0, "--lr-patience", "Epochs without a better validation loss after which "
                                     "the learning rate is cut by 0.3 (and again after as many more); 0 keeps "
                                     "it.", 0, 10_000),
    learning_rate: float = number_option(1e-3, "--learning-rate", "Adam's learning rate.", 0.0, None,
                                         open_low=True),
    seed: int = seed_option(),
    force: bool = force_option(),
    json_out: bool = json_option(),
) -> None:
    """Train the CNN of figure 6.10 (one model on the whole dataset; with --folds, k-fold
    cross-validation first)."""
    from seacam.io import atomic_write_text, dumps_json
    from seacam.thermal.chips import read_dataset
    from seacam.thermal.classifier import TrainSettings, cross_validate, evaluate, save_model, train

    if bits not in (8, 16):
        raise BadInputError("--bits", f"must be 8 or 16, got {bits}")
    _check_out(out, ["model.pt", "model.json", "model.onnx"] + (["cv.json"] if folds else []), force)
    data = read_dataset(dataset)
    chips = data.chips(bits)
    settings = TrainSettings(use_area=not no_area, bits=bits, dropout=dropout, patience=patience,
                             max_epochs=max_epochs, chip_scale=chip_scale, jitter=jitter, average_views=average_views,
                             class_weight=class_weight, learning_rate=learning_rate, lr_patience=lr_patience,
                             seed=seed)
    report = {}
    if folds:
        def progress(run, fold, accuracy):
            print(f"run {run + 1}/{runs} fold {fold + 1}/{folds}: accuracy {accuracy:.3f}", file=sys.stderr)

        report["cv"] = cross_validate(chips, data.areas_m2, data.labels, data.classes, data.groups, settings,
                                      folds, runs, progress)
        atomic_write_text(out / "cv.json", dumps_json(report["cv"]))
    model = train(chips, data.areas_m2, data.labels, data.classes, settings)
    model.summary = {**model.summary, "dataset": str(dataset), "chip": {k: data.meta.get(k) for k in
                                                                         ("largest_object_m", "margin_m", "input_px")}}
    save_model(model, out)
    report["train"] = evaluate(model, chips, data.areas_m2, data.labels)
    report["model"] = model.summary
    if json_out:
        _print_json(report)
        return
    if folds:
        cv = report["cv"]
        print(f"{folds}-fold x {runs}: accuracy {cv['accuracy_mean']:.3f} +- {cv['accuracy_std']:.3f}, "
              f"ECE {cv['ece']:.3f}")
    print(f"{out}: model of {len(data)} chips, {model.summary['epochs']} epochs, temperature "
          f"{model.temperature:.2f}")


@app.command("evaluate")
def evaluate_command(
    model: Path = typer.Argument(..., help="Model folder (seacam thermal train)."),
    dataset: Path = typer.Argument(..., help="Labelled dataset folder."),
    onnx: bool = typer.Option(False, "--onnx", help="Run the ONNX model with onnxruntime instead of PyTorch."),
    json_out: bool = json_option(),
) -> None:
    """Accuracy, per-class recall, confusion matrix and calibration error on a dataset."""
    from seacam.thermal.chips import read_dataset
    from seacam.thermal.classifier import OnnxClassifier, evaluate, load_model

    classifier = OnnxClassifier(model) if onnx else load_model(model)
    settings = classifier.model.settings if onnx else classifier.settings
    data = read_dataset(dataset)
    known = [c for c in data.classes if c in classifier.classes]
    if len(known) != len(data.classes):
        raise BadInputError("DATASET", f"classes {sorted(set(data.classes) - set(known))} are not the model's "
                            f"{classifier.classes}")
    labels = [classifier.classes.index(data.classes[i]) for i in data.labels]
    result = evaluate(classifier, data.chips(settings.bits), data.areas_m2, labels)
    if json_out:
        _print_json(result)
        return
    print(f"accuracy {result['accuracy']:.3f} on {result['count']} chips, ECE {result['ece']:.3f}")
    for c, r in result["recall"].items():
        print(f"  recall {c}: {'-' if r is None else f'{r:.3f}'}")


@app.command("run")
def run_command(
    frames: List[Path] = typer.Argument(..., help=FRAMES_HELP),
    model: Path = typer.Option(..., "--model", help="Model folder (seacam thermal train).", file_okay=False),
    poses: Path = typer.Option(..., "--poses", help=POSES_HELP),
    camera: str = typer.Option("flir-tau2-19mm", "--camera", help="Camera: a built-in name or a camera TOML file.",
                               metavar="NAME|FILE.toml"),
    out: Path = out_dir_option("Folder for detections.csv, tracks.geojson, alerts.csv, annotated/.", required=True),
    person_alert: float = number_option(0.2, "--person-alert", "P(person) of a track that raises an alert "
                                        "(lower than for other classes, 6.5).", 0.0, 1.0, open_low=True),
    method: str = _method_option(),
    model_scale: Optional[int] = _model_scale_option(),
    range_counts: Optional[str] = _range_option(),
    clip_fraction: float = _clip_option(),
    annotate: bool = _annotate_option(),
    force: bool = force_option(),
    json_out: bool = json_option(),
) -> None:
    """The live pipeline: detect, classify, track by position on the sea, alert for people."""
    from seacam.thermal.classifier import load_model
    from seacam.thermal.pipeline import run_stream

    load_model(model)  # a bad model folder fails before any frame is read
    found, table, spec = _frames_and_poses(frames, poses, camera)
    _check_out(out, ["detections.csv", "tracks.geojson", "alerts.csv"], force)
    norm = _normalisation(found, range_counts, clip_fraction)
    config = _pipeline_config(method, person_alert, 200, annotate, model_scale)
    summary = run_stream(found, table, spec, norm, config, out, model, force,
                         settings={"camera": camera, "poses": str(poses), "model": str(model), "method": method,
                                   "model_scale": config.detector.model_scale, "person_alert": person_alert})
    _report(summary, out, json_out)
