"""Thermal search and rescue (thesis chapter 6) end to end: the simulator's chapter-6
flight (FLIR Tau2 near nadir at 235-250 m, boat, pallet, a person changing pose, a buoy,
motion blur on) through the GMM detector against ground truth, the CNN of figure 6.10 in
5-fold cross-validation (with area / without / 16 bit), the live pipeline's speed, and
the real HIT-UAV thermal images (shared/data/hit-uav) in 5-fold cross-validation beside
a gradient-boosting baseline on hand-made chip features, the same folds of each run.

    python benchmarks/thermal.py [--quick] [--sim DIR ...] [--work DIR] [--hituav-only]

``--quick``: 2 repetitions of the cross-validation instead of 10 (the no-area and 16-bit
variants 1; HIT-UAV as the main variant), at most 30 epochs with patience 8 instead of 500 and 50 (HIT-UAV: 60 and 10,
where its falling learning rate settles within them). The flight is
rendered for ``--seeds`` over ``--frames`` frames each, only its passes over the objects
(about a tenth of the frames, ``seacam.thermal.simdata.render_windows``), into ``--work``
(kept: a second run renders nothing); ``--sim`` takes rendered sequences instead
(``seacam sim render thermal-flight --out DIR --seed S``, or a folder of pass_* folders).
``--hituav-only``: the HIT-UAV part alone (no flight; its JSON has the hituav_ fields).
``--pipeline-only``: pipeline_fps alone, on the first passes of the first seed's flight
holding ``--pipeline-frames`` frames (rendered into the same cache), a model trained on
their detections with the --quick settings (or ``--model DIR``), timed ``--repeats``
times; ``--profile`` adds the per-stage CPU milliseconds a frame (cProfile). It rebuilds
``--work``'s sim-dataset as the full run does: do not run both on one --work at once.

Last line: JSON with accuracy_mean, accuracy_std (area, 8 bit), accuracy_no_area,
accuracy_16bit, human_recall, detection_recall (per class too), pipeline_fps (640 x 512,
detection + classification + tracking, one core; pipeline_cpu_fps by CPU time),
contrast_area_accuracy_8bit/16bit (gradient boosting on peak contrast and area alone),
hituav_cv_accuracy, hituav_baseline_accuracy (and hituav_recall, hituav_confusion, hituav_ece,
hituav_cpu_s, hituav_input_px, each fold's accuracy and best/last epoch), ece, the validation accuracies. Thesis: 92.5% (area), 92.0% (no area), 92.1% (16 bit).
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from seacam.geometry import load_camera  # noqa: E402
from seacam.geometry.poses import camera_from_pose  # noqa: E402
from seacam.io.poses import Pose, PoseTable  # noqa: E402
from seacam.thermal.chips import chip_meta, read_dataset, write_dataset  # noqa: E402
from seacam.thermal.classifier import TrainSettings, cross_validate, fold_indices, train  # noqa: E402
from seacam.thermal.detect import Detector  # noqa: E402
from seacam.thermal.frames import load_thermal, normalisation_of  # noqa: E402
from seacam.thermal.importer import hituav_pose_rows, import_coco  # noqa: E402
from seacam.thermal.pipeline import PipelineConfig, frame_objects, track  # noqa: E402
from seacam.sim.scene_file import load_scene  # noqa: E402
from seacam.thermal.simdata import labelled_objects, render_windows, sim_frames, truth_pose_rows, view_windows  # noqa: E402

cv2.setNumThreads(1)
ROOT = Path(__file__).resolve().parents[1]
HITUAV = ROOT.parent / "shared" / "data" / "hit-uav"
SIM_CLASSES = ["boat", "person", "buoy", "pallet"]  # the thesis's four


def log(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def table_of(rows) -> PoseTable:
    return PoseTable(tuple(Pose(r[0], r[1], r[2], r[3], r[4], (r[5], r[6], r[7])) for r in rows))


def sim_dataset(flights, work: Path, config: PipelineConfig, spec) -> dict:
    """Detect through each flight's passes (a new background model each) against the
    truth, one 16 -> 8 bit mapping per flight; the labelled detections become one dataset
    folder (cached in ``work``)."""
    folder = work / "sim-dataset"  # rebuilt each run: it follows the detector
    shutil.rmtree(folder, ignore_errors=True)
    rows, chips8, chips16 = [], [], []
    found, total, false, frames_n, seconds = {}, {}, 0, 0, 0.0
    for k, passes in enumerate(flights):
        sequences = [[f for f in sim_frames(Path(p)) if f.path.with_suffix(".json").is_file()] for p in passes]
        norm = normalisation_of(load_thermal(f) for frames in sequences for f in frames)
        for frames in sequences:
            poses = table_of(truth_pose_rows(frames))
            start = time.perf_counter()
            result = labelled_objects(frames, poses, spec, norm, config)
            seconds += time.perf_counter() - start
            frames_n += len(frames)
            for r in result["rows"]:
                r["chip"] = f"s{k}_{r['chip']}"
                r["frame"] = f"s{k}/{r['frame']}"
            rows += result["rows"]
            chips8 += result["chips8"]
            chips16 += result["chips16"]
            for c, n in result["total"].items():
                total[c] = total.get(c, 0) + n
                found[c] = found.get(c, 0) + result["found"].get(c, 0)
            false += result["false"]
        log(f"flight {k}: {sum(map(len, sequences))} frames in {len(sequences)} passes, {len(rows)} labelled objects "
            f"so far, found {found} of {total}, {false} detections on no object")
    write_dataset(folder, rows, chips8, chips16, chip_meta(config.chips, [c for c in SIM_CLASSES
                                                                          if any(r["label"] == c for r in rows)],
                                                           "seacam sim thermal-flight"))
    stats = {"found": found, "total": total, "false": false, "frames": frames_n, "detect_seconds": seconds}
    return stats


# HIT-UAV's chips: an 8 m window (cars, not buses, are the largest objects: 6 m with 1 m
# each side; with the 25 mm lens a car's box is ~6.3 m long at the median, blur and
# rotation in it). The side that keeps the camera's resolution at the median chip's ground
# pixel (importer.coco_ground_pixels_m, chips.resolving_input_px) is 96 px with the
# 25 mm lens (0.084 m); 96-px chips cost five times the 48-px ones' training CPU and, all
# five folds measured, gained 0.0043 on the validation splits (within their spread), so the
# side is capped at HITUAV_INPUT_PX (0.167 m a chip pixel: a person's ~1 m box 6 px
# across; docs/thermal.md). 64 px was measured on fold 1's validation split (the test fold
# unseen): 0.931 against 48 px's 0.940, at 2.7 times the CPU (48 epochs against 34), so 48
# stays
HITUAV_CAMERA = "dji-zenmuse-xt2-25mm.toml"
HITUAV_INPUT_PX = 48
HITUAV_CHIPS = dict(largest_object_m=6.0, margin_m=1.0)
# the view average: chosen on the validation splits (docs/thermal.md); off for the live
# pipeline's simulator model, where it would cost eight network passes a chip
HITUAV_TRAIN = dict(average_views=True)
# Adam at 3e-3, cut by 0.3 after 4 epochs without a better validation loss: at one rate of
# 1e-3 the quick run's best epoch was its last (27-30 of 30) in every fold; chosen on fold
# 1's validation split (docs/thermal.md). --quick: at most 60 epochs, patience 10 (the
# full run 500 and 50), so that the best epoch comes well before the last
HITUAV_TRAIN = dict(HITUAV_TRAIN, learning_rate=3e-3, lr_patience=4)
# dropout 0.2, the thesis's other setting (6.3.2): on the validation splits 0.9548 against
# 0.9397 at 0.5 and 0.9456 at 0.1 (the same folds and seeds; docs/thermal.md)
HITUAV_TRAIN = dict(HITUAV_TRAIN, dropout=0.2)
HITUAV_QUICK = dict(max_epochs=60, patience=10)


def hituav_dataset(work: Path) -> Path:
    folder = work / "hituav-dataset"  # rebuilt each run: it follows the importer
    shutil.rmtree(folder, ignore_errors=True)
    from seacam.io.poses import POSE_COLUMNS, read_pose_table
    from seacam.io.tables import csv_text
    from seacam.thermal.chips import ChipConfig, resolving_input_px
    from seacam.thermal.importer import coco_ground_pixels_m

    names = sorted(p.name for p in (HITUAV / "images").iterdir())
    poses = work / "hituav-poses.csv"
    poses.write_text(csv_text(POSE_COLUMNS, hituav_pose_rows(names, 45.75, 126.63)))
    table = read_pose_table(poses)
    spec = load_camera(ROOT / "benchmarks" / "cameras" / HITUAV_CAMERA)
    pixel_m = float(np.median(coco_ground_pixels_m(HITUAV / "val.json", HITUAV / "images", table, spec)))
    config = ChipConfig(**HITUAV_CHIPS)
    resolving = resolving_input_px(config, pixel_m)
    config = ChipConfig(**HITUAV_CHIPS, input_px=min(resolving, HITUAV_INPUT_PX))
    log(f"HIT-UAV: median ground pixel {pixel_m:.3f} m ({HITUAV_CAMERA}), chips of {config.input_px} px over "
        f"{config.largest_object_m + 2 * config.margin_m:g} m (resolving: {resolving} px)")
    rows, chips, classes = import_coco(HITUAV / "val.json", HITUAV / "images", table, spec, config)
    write_dataset(folder, rows, chips, None, chip_meta(config, classes, "HIT-UAV val (Suo et al. 2023, CC BY 4.0)"))
    return folder


def chip_features(chips: np.ndarray, areas: np.ndarray) -> np.ndarray:
    """Hand-made features of each chip: log area, the centre's contrast and spread, the
    warm blob's size, elongation and fill by Otsu threshold, a radial profile."""
    feats = []
    for chip in chips:
        c = chip.astype(np.float32)
        c = c - np.median(c)
        s = c.shape[0]
        centre = c[s // 3: 2 * s // 3, s // 3: 2 * s // 3]
        mask = (c > max(5.0, 0.5 * c.max())).astype(np.uint8)
        count, labels, stats, _ = cv2.connectedComponentsWithStats(mask)
        mid = labels[s // 2, s // 2] or (1 + int(np.argmax(stats[1:, 4])) if count > 1 else 0)
        w, h, n = (stats[mid, 2], stats[mid, 3], stats[mid, 4]) if mid else (0, 0, 0)
        v, u = np.mgrid[0:s, 0:s]
        r = np.hypot(u - s / 2, v - s / 2)
        profile = [float(c[(r >= a) & (r < a + s / 8)].mean()) for a in np.arange(0, s / 2, s / 8)]
        feats.append([centre.max(), centre.mean(), centre.std(), c.std(), n, w, h, max(w, h) / max(1, min(w, h)),
                      n / max(1, w * h), *profile])
    return np.column_stack([np.log(areas), np.array(feats)])


def baseline_cv(data, folds: int, seed: int) -> float:
    """Gradient boosting on :func:`chip_features`, the same folds as the CNN's first run."""
    from sklearn.ensemble import HistGradientBoostingClassifier

    x = chip_features(data.chips8, data.areas_m2)
    accuracy = []
    for test in fold_indices(data.groups, folds, seed):
        train_i = np.setdiff1d(np.arange(len(data)), test)
        model = HistGradientBoostingClassifier(random_state=seed).fit(x[train_i], data.labels[train_i])
        accuracy.append(float(np.mean(model.predict(x[test]) == data.labels[test])))
    return float(np.mean(accuracy))


def contrast_cv(data, folds: int, seed: int) -> dict:
    """Gradient boosting on two numbers a chip, its peak contrast over its median and its
    log area, 8 bit against 16 bit, the CNN's first folds: how much of the class the
    brightness alone gives away in each bit depth (the simulator gives each class one
    temperature; the 8-bit mapping saturates the hot ones)."""
    from sklearn.ensemble import HistGradientBoostingClassifier

    result = {}
    for bits in (8, 16):
        c = data.chips(bits).astype(np.float32).reshape(len(data), -1)
        x = np.column_stack([c.max(axis=1) - np.median(c, axis=1), np.log(data.areas_m2)])
        accuracy = []
        for test in fold_indices(data.groups, folds, seed):
            train_i = np.setdiff1d(np.arange(len(data)), test)
            model = HistGradientBoostingClassifier(random_state=seed).fit(x[train_i], data.labels[train_i])
            accuracy.append(float(np.mean(model.predict(x[test]) == data.labels[test])))
        result[bits] = float(np.mean(accuracy))
    return result


def hituav_part(work: Path, settings: TrainSettings, folds: int, runs: int, quick: bool) -> dict:
    """The real HIT-UAV chips: the CNN in ``folds``-fold cross-validation repeated ``runs``
    times (folds by image, each run its own split and seeds) and the gradient-boosting
    baseline on each run's folds; the JSON's hituav_ fields (accuracies: means over runs)."""
    hituav = read_dataset(hituav_dataset(work))
    training = {**HITUAV_TRAIN, **(HITUAV_QUICK if quick else {})}
    log(f"HIT-UAV: {len(hituav)} chips {dict(zip(hituav.classes, np.bincount(hituav.labels).tolist()))}, "
        f"chips {HITUAV_CHIPS}, training {training}")
    start = time.process_time()
    h_cv = cross_validate(hituav.chips8, hituav.areas_m2, hituav.labels, hituav.classes, hituav.groups,
                          replace(settings, **training), folds, runs,
                          lambda r, k, a: log(f"  HIT-UAV run {r + 1} fold {k + 1}: {a:.3f}"))
    cpu = time.process_time() - start
    log(f"HIT-UAV CNN: {h_cv['accuracy_mean']:.4f} +- {h_cv['accuracy_std']:.4f} (runs {h_cv['accuracy_runs']}, "
        f"validation {h_cv['val_accuracy_mean']:.4f}, {cpu:.0f} s CPU, "
        f"best epoch {h_cv['best_epochs']} of {h_cv['epochs']}), "
        f"recall {h_cv['recall']}, confusion {h_cv['confusion']}")
    try:
        # the seeds cross_validate gives each run's split
        baseline_runs = [baseline_cv(hituav, folds, settings.seed + 1000 * run) for run in range(runs)]
        baseline = float(np.mean(baseline_runs))
        log(f"HIT-UAV gradient boosting on chip features: {baseline:.4f} (runs {baseline_runs})")
    except ImportError:
        baseline, baseline_runs = None, None
        log("scikit-learn is not installed: no gradient-boosting baseline")
    return {"hituav_cv_accuracy": h_cv["accuracy_mean"], "hituav_cv_accuracy_std": h_cv["accuracy_std"],
            "hituav_cv_accuracy_runs": h_cv["accuracy_runs"], "hituav_baseline_accuracy": baseline,
            "hituav_baseline_accuracy_runs": baseline_runs,
            "hituav_ece": h_cv["ece"], "hituav_val_accuracy": h_cv["val_accuracy_mean"],
            "hituav_recall": h_cv["recall"], "hituav_confusion": h_cv["confusion"], "hituav_classes": h_cv["classes"],
            "hituav_best_epochs": h_cv["best_epochs"], "hituav_epochs": h_cv["epochs"],
            "hituav_fold_accuracy": h_cv["fold_accuracy"], "hituav_cpu_s": cpu, "hituav_runs": runs,
            "hituav_input_px": int(hituav.chips8.shape[1]), **{f"hituav_{k}": v for k, v in training.items()}}


def pipeline_inputs(folders, model, n: int) -> dict:
    """The first ``n`` frames of ``folders`` in memory with their poses and 16 -> 8 bit
    mapping, and the model as the live pipeline runs it: saved, and its ONNX export
    loaded by ``live_classifier``."""
    import tempfile

    from seacam.thermal.classifier import save_model
    from seacam.thermal.pipeline import live_classifier

    frames = [f for folder in folders for f in sim_frames(Path(folder)) if f.path.with_suffix(".json").is_file()][:n]
    images = [load_thermal(f) for f in frames]
    with tempfile.TemporaryDirectory() as folder:
        save_model(model, Path(folder))
        classifier = live_classifier(Path(folder))
    return {"frames": frames, "images": images, "poses": table_of(truth_pose_rows(frames)),
            "norm": normalisation_of(iter(images)), "classifier": classifier}


def run_pipeline(inputs: dict, config: PipelineConfig, spec) -> list[dict]:
    """Pose -> camera, detection, chips, classification and tracking through the frames
    of :func:`pipeline_inputs`, a new background model: the tracks."""
    classifier, poses = inputs["classifier"], inputs["poses"]
    detector = Detector(config.detector)
    records = []
    for f, image in zip(inputs["frames"], inputs["images"]):
        pose = poses.for_frame(f.name)
        objects, _, _ = frame_objects(detector, image, inputs["norm"], camera_from_pose(spec, pose), config.chips,
                                      (8,))
        if objects:
            p = classifier.probabilities(np.stack([o["chip8"] for o in objects]),
                                         np.array([o["geometry"].area_m2 for o in objects]))
            for o, q in zip(objects, p):
                records.append({"frame": f.name, "time_s": pose.time_s,
                                "lat_deg": o["geometry"].lat_deg, "lon_deg": o["geometry"].lon_deg,
                                **{f"p_{c}": float(x) for c, x in zip(classifier.classes, q)}})
    return track(records, classifier.classes, config)


def pipeline_fps(folders, model, config: PipelineConfig, spec, n: int) -> tuple[float, float]:
    """Frames per second of :func:`run_pipeline` over the first ``n`` frames of
    ``folders``, frames in memory: (wall clock, CPU time of this process)."""
    inputs = pipeline_inputs(folders, model, n)
    start, cpu = time.perf_counter(), time.process_time()
    run_pipeline(inputs, config, spec)
    return len(inputs["frames"]) / (time.perf_counter() - start), len(inputs["frames"]) / (time.process_time() - cpu)


# the per-stage table: (stage, the profiled functions whose time it is). Python functions
# count with what they call (cumulative), OpenCV's and numpy's own calls by themselves
PROFILE_STAGES = [
    ("pose -> camera", [("poses.py", "for_frame"), ("poses.py", "camera_from_pose")]),
    ("16 -> 8 bit", [("frames.py", "to_8bit")]),
    ("FFC check (median)", [("detect.py", "_median_u8")]),
    ("flatten (sea pattern)", [("detect.py", "flatten")]),
    ("GMM learn+search", [("detect.py", "_apply")]),
    ("GMM restart", [("detect.py", "_restart")]),
    ("GMM blocks <-> pixels", [("detect.py", "model_input"), ("detect.py", "full_resolution_mask")]),
    ("noise estimate", [("detect.py", "_centre_and_mad_u8")]),
    ("morphology", [("~", "<morphologyEx>")]),  # the mask's threshold (also the block test's) in the rows that call it
    ("components + boundary", [("detect.py", "_blobs")]),
    ("geometry", [("objects.py", "objects_geometry")]),
    ("chips", [("chips.py", "cut_chip"), ("chips.py", "chip_side_px")]),
    ("ONNX classification", [("classifier.py", "probabilities")]),
    ("tracking", [("pipeline.py", "track")]),
]


def pipeline_profile(folders, model, config: PipelineConfig, spec, n: int) -> dict:
    """CPU milliseconds a frame of each stage of :func:`run_pipeline` (cProfile with the
    process's CPU clock; the profiler's own cost inflates the many small Python calls, so
    the table ranks the stages and the fps runs give the speed). "components +
    boundary" is ``_blobs`` less the morphology it calls."""
    import cProfile
    import pstats

    inputs = pipeline_inputs(folders, model, n)
    profiler = cProfile.Profile(time.process_time)
    profiler.runcall(run_pipeline, inputs, config, spec)
    stats = pstats.Stats(profiler).stats
    frames = len(inputs["frames"])

    def seconds(where, name):
        total = 0.0
        for (path, _, function), (_, _, own, cumulative, _) in stats.items():
            if path.endswith(where) and (name in function if path == "~" else function == name):
                total += own if path == "~" else cumulative
        return total

    table = {stage: 1000.0 * sum(seconds(w, f) for w, f in parts) / frames for stage, parts in PROFILE_STAGES}
    table["components + boundary"] -= table["morphology"]  # the noise estimate is the detector's, not _blobs's
    table["total (profiled)"] = 1000.0 * sum(s[2] for s in stats.values()) / frames
    log("stage                       CPU ms a frame (cProfile)")
    for stage, ms in table.items():
        log(f"  {stage:26s} {ms:7.3f}")
    return table


def pipeline_flight(seed: int, frames: int, n: int, work: Path) -> list[Path]:
    """The first passes of flight ``seed`` (of ``frames`` frames) holding at least ``n``
    frames, rendered into the folder the full run renders the flight into (frames there
    are kept; the passes' windows are kept beside them in windows.json)."""
    scene = load_scene("thermal-flight")
    folder = work / f"flight-{seed}-{frames}"
    cache = folder / "windows.json"
    if cache.is_file():
        windows = [tuple(w) for w in json.loads(cache.read_text())]
    else:
        windows = view_windows(scene, frames)
        folder.mkdir(parents=True, exist_ok=True)
        cache.write_text(json.dumps(windows))
    taken, count = [], 0
    for first, last in windows:
        if count >= n:
            break
        taken.append((first, last))
        count += last - first + 1
    start = time.process_time()
    passes = render_windows(scene, seed, taken, folder)
    log(f"seed {seed}: the first {len(taken)} passes, {count} frames ({time.process_time() - start:.0f} s CPU to render)")
    return passes


def pipeline_only(args, config: PipelineConfig, spec, settings: TrainSettings) -> dict:
    """``pipeline_fps`` alone: the first ``--pipeline-frames`` frames of the first seed's
    flight, a model trained (the --quick settings) on their labelled detections, then the
    live pipeline timed ``--repeats`` times; ``--profile`` adds a per-stage CPU table."""
    passes = pipeline_flight(args.seeds[0], args.frames, args.pipeline_frames, Path(args.work))
    stats = sim_dataset([passes], Path(args.work), config, spec)  # the detection recall, and the chips to train on
    if args.model:
        from seacam.thermal.classifier import load_model

        model = load_model(Path(args.model))
        log(f"model: {args.model} {model.classes}")
    else:
        data = read_dataset(Path(args.work) / "sim-dataset")
        start = time.process_time()
        model = train(data.chips8, data.areas_m2, data.labels, data.classes, replace(settings, max_epochs=30, patience=8))
        log(f"model: {len(data)} chips {data.classes}, trained in {time.process_time() - start:.0f} s CPU")
    runs = [pipeline_fps(passes, model, config, spec, args.pipeline_frames) for _ in range(args.repeats)]
    for wall, cpu in runs:
        log(f"pipeline: {wall:.1f} frames/s wall clock, {cpu:.1f} frames/s of CPU time")
    figures = {"pipeline_fps": float(np.median([r[0] for r in runs])),
               "pipeline_cpu_fps": float(np.median([r[1] for r in runs])),
               "pipeline_cpu_fps_runs": [r[1] for r in runs], "pipeline_frames": min(stats["frames"], args.pipeline_frames),
               "detection_found": sum(stats["found"].values()), "detection_total": sum(stats["total"].values()),
               "detection_false": stats["false"]}
    if args.profile:
        figures["stage_cpu_ms_per_frame"] = pipeline_profile(passes, model, config, spec, args.pipeline_frames)
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 repetitions, short training")
    parser.add_argument("--sim", nargs="*", help="rendered thermal-flight sequences to reuse")
    parser.add_argument("--work", default="/tmp/seacam-thermal-bench", help="cache folder")
    # the aircraft circles (a lap ~785 frames) and has the objects in view ~70 frames of
    # each, ~4 of them: 2 flights of 4000 frames give ~2,600 labelled objects
    parser.add_argument("--seeds", type=int, nargs="*", default=[6, 7], help="seeds to render")
    parser.add_argument("--frames", type=int, default=4000, help="frames of each flight")
    parser.add_argument("--hituav-only", action="store_true", help="the HIT-UAV part alone")
    parser.add_argument("--pipeline-only", action="store_true", help="pipeline_fps alone (first frames of a flight)")
    parser.add_argument("--pipeline-frames", type=int, default=300, help="frames --pipeline-only times")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs of the pipeline (median reported)")
    parser.add_argument("--profile", action="store_true", help="--pipeline-only: per-stage CPU ms a frame")
    parser.add_argument("--model", help="--pipeline-only: a saved model folder instead of training one")
    args = parser.parse_args()
    began = time.perf_counter()
    import torch

    torch.set_num_threads(1)
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    spec = load_camera("flir-tau2-19mm")
    config = PipelineConfig()
    runs, folds = (2, 5) if args.quick else (10, 5)
    # chip_scale "dataset", no jitter: chosen on the validation splits over per-chip
    # scaling with jitter (sim 0.992 against 0.843, HIT-UAV 0.918 against 0.911; docs)
    settings = TrainSettings()
    if args.quick:
        settings = replace(settings, max_epochs=30, patience=8)
    if args.hituav_only:
        figures = hituav_part(work, settings, folds, runs, args.quick)
        print(json.dumps({**figures, "quick": args.quick, "max_epochs": settings.max_epochs,
                          "patience": settings.patience, "seconds": time.perf_counter() - began}))
        return
    if args.pipeline_only:
        figures = pipeline_only(args, config, spec, settings)
        print(json.dumps({**figures, "seconds": time.perf_counter() - began}))
        return
    if args.sim:
        flights = [sorted(Path(s).glob("pass_*")) or [Path(s)] for s in args.sim]
    else:
        scene = load_scene("thermal-flight")
        flights = []
        for seed in args.seeds:
            start = time.perf_counter()
            windows = view_windows(scene, args.frames)
            flights.append(render_windows(scene, seed, windows, work / f"flight-{seed}-{args.frames}"))
            log(f"seed {seed}: {sum(b - a + 1 for a, b in windows)} of {args.frames} frames in {len(windows)} passes "
                f"({time.perf_counter() - start:.0f} s)")
    stats = sim_dataset(flights, work, config, spec)
    data = read_dataset(work / "sim-dataset")
    counts = {c: int(np.sum(data.labels == i)) for i, c in enumerate(data.classes)}
    log(f"sim dataset: {len(data)} labelled objects {counts}")

    def cv(name, chips, s, n_runs):
        start = time.perf_counter()
        result = cross_validate(chips, data.areas_m2, data.labels, data.classes, data.groups, s, folds, n_runs,
                                lambda r, k, a: log(f"  {name} run {r + 1} fold {k + 1}: {a:.3f}"))
        log(f"{name}: {result['accuracy_mean']:.4f} +- {result['accuracy_std']:.4f} "
            f"({time.perf_counter() - start:.0f} s), recall {result['recall']}, confusion {result['confusion']}")
        return result

    main_cv = cv("area, 8 bit", data.chips8, settings, runs)
    no_area = cv("no area, 8 bit", data.chips8, replace(settings, use_area=False), 1 if args.quick else runs)
    bits16 = cv("area, 16 bit", data.chips16, replace(settings, bits=16), 1 if args.quick else runs)
    model = train(data.chips8, data.areas_m2, data.labels, data.classes, settings)
    # timed --repeats times, the median reported (as --pipeline-only does): the first run
    # also pays for loading the numba kernels and the ONNX session
    timed = [pipeline_fps(flights[0], model, config, spec, 200 if args.quick else 1000) for _ in range(args.repeats)]
    fps, cpu_fps = float(np.median([t[0] for t in timed])), float(np.median([t[1] for t in timed]))
    log(f"pipeline: {fps:.1f} frames/s wall clock, {cpu_fps:.1f} frames/s of CPU time (median of {len(timed)} runs, "
        f"CPU frames/s each {[round(t[1], 1) for t in timed]}; one core, shared machine)")
    brightness = contrast_cv(data, folds, settings.seed)
    log(f"peak contrast + area alone (gradient boosting): 8 bit {brightness[8]:.4f}, 16 bit {brightness[16]:.4f}")

    hituav = hituav_part(work, settings, folds, runs, args.quick)
    recall = {c: stats["found"].get(c, 0) / n for c, n in stats["total"].items() if n}
    found_all = sum(stats["found"].values()) / max(1, sum(stats["total"].values()))
    person = "person" if "person" in data.classes else data.classes[0]
    print(json.dumps({
        "accuracy_mean": main_cv["accuracy_mean"], "accuracy_std": main_cv["accuracy_std"],
        "accuracy_no_area": no_area["accuracy_mean"], "accuracy_16bit": bits16["accuracy_mean"],
        "human_recall": main_cv["recall"][person], "detection_recall": found_all,
        "detection_recall_per_class": recall, "false_detections_per_frame": stats["false"] / stats["frames"],
        "labelled_objects": len(data), "pipeline_fps": fps, "pipeline_cpu_fps": cpu_fps,
        "pipeline_cpu_fps_runs": [t[1] for t in timed],
        "contrast_area_accuracy_8bit": brightness[8], "contrast_area_accuracy_16bit": brightness[16], **hituav, "ece": main_cv["ece"],
        "confusion": main_cv["confusion"], "classes": data.classes, "runs": runs, "folds": folds,
        "quick": args.quick, "max_epochs": settings.max_epochs, "patience": settings.patience,
        "chip_scale": settings.chip_scale, "jitter": settings.jitter,
        "sim_val_accuracy": main_cv["val_accuracy_mean"], "seconds": time.perf_counter() - began,
    }))


if __name__ == "__main__":
    main()
