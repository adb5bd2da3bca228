"""Scoring horizon detectors on the real infrared sea horizons (../shared/data/ir-horizon).

Per image the error is the mean over every column between the first and last truth point
of |detected row - truth row|, the truth polyline (13 points) interpolated linearly at each
column and the detected skyline likewise. The figures: the mean of that over the images
(``mean_abs_err_px``) and the fraction of images whose error is at most 3 px
(``within_3px_rate``).

The sea ranker is learned from these same images, so it is scored only on images it was not
trained on: 5-fold cross-validation split by time (:func:`time_folds`: the images in the
order they were taken, by the capture time their file names carry, cut into 5 contiguous
blocks, so that neighbouring frames of one sequence never sit on both sides of a split),
the ranker refitted on the other four folds each time. The thesis method (Otsu threshold)
needs no training and is scored on all images.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from seacam.attitude.skyline.detect import detect_skyline
from seacam.attitude.skyline.threshold import threshold_skyline
from seacam.attitude.skyline.types import DetectedSkyline, SkylineDetectConfig
from seacam.attitude.skyline.image import grey_downscaled, work_factor
from seacam.attitude.skyline.ranker import HorizonRanker, fit_ranker
from seacam.attitude.skyline.sea import (
    SEA_WORK_WIDTH_PX,
    candidate_features,
    sea_candidates,
    sea_horizon,
)
from seacam.errors import BadInputError

__all__ = ["IrHorizon", "load_ir_horizons", "skyline_error_px", "candidate_training_data",
           "evaluate_ir_horizon", "time_folds", "FOLDS"]

FOLDS = 5
WITHIN_PX = 3.0


@dataclass(frozen=True)
class IrHorizon:
    """One image of the set: its path, pixels (H, W) uint8 and truth polyline (13,) x, y."""

    path: Path
    image: np.ndarray
    truth_x: np.ndarray
    truth_y: np.ndarray


def load_ir_horizons(data_dir: str | Path) -> list[IrHorizon]:
    """The images and truth of ``data_dir`` (``horizon_truth.jsonl`` + ``images/``)."""
    data_dir = Path(data_dir)
    truth_file = data_dir / "horizon_truth.jsonl"
    if not truth_file.is_file():
        raise BadInputError("data_dir", f"has no horizon_truth.jsonl: {data_dir}")
    items = []
    for number, line in enumerate(truth_file.read_text().splitlines()):
        if not line.strip():
            continue
        record = json.loads(line)
        path = data_dir / record["image"]
        image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise BadInputError("image", "unreadable", f"{truth_file}:{number + 1}: {path}")
        items.append(IrHorizon(path, image, np.asarray(record["x"], float), np.asarray(record["y"], float)))
    return items


def skyline_error_px(columns: np.ndarray, rows: np.ndarray, truth_x: np.ndarray,
                     truth_y: np.ndarray) -> float:
    """Mean |detected - truth| over every column between the first and last truth point."""
    grid = np.arange(int(np.ceil(truth_x.min())), int(np.floor(truth_x.max())) + 1, dtype=float)
    truth = np.interp(grid, truth_x, truth_y)
    detected = np.interp(grid, columns, rows)
    return float(np.mean(np.abs(detected - truth)))


def _line_error_px(item: IrHorizon, slopes: np.ndarray, offsets: np.ndarray, factor: int,
                   small_width: int) -> np.ndarray:
    """Error (N,) of candidate lines of the working image against the truth."""
    grid = np.arange(int(item.truth_x.min()), int(item.truth_x.max()) + 1, dtype=float)
    truth = np.interp(grid, item.truth_x, item.truth_y)
    x_small = (grid + 0.5) / factor - 0.5
    rows_small = offsets[:, None] + slopes[:, None] * (x_small[None, :] - (small_width - 1) / 2)
    rows = (rows_small + 0.5) * factor - 0.5
    return np.mean(np.abs(rows - truth[None, :]), axis=1)


def candidate_training_data(items: list[IrHorizon], max_roll_deg: float = 15.0):
    """(features, errors) per image: each image's candidate features (N, F) and errors (N,)."""
    features, errors = [], []
    for item in items:
        factor = work_factor(item.image.shape[1], SEA_WORK_WIDTH_PX)
        small = grey_downscaled(item.image, factor, str(item.path))
        c = sea_candidates(small, max_roll_deg)
        features.append(candidate_features(c))
        errors.append(_line_error_px(item, c.slopes, c.offsets, factor, small.shape[1]))
    return features, errors


def time_folds(items: list[IrHorizon], folds: int = FOLDS) -> np.ndarray:
    """Fold (N,) of each image: contiguous blocks of the images in capture order (their
    file names, ``YYYY-MM-DD-hh-mm-ss.png``, sort by time), of sizes differing by at most 1."""
    order = np.argsort([item.path.name for item in items], kind="stable")
    fold_of = np.empty(len(items), dtype=int)
    fold_of[order] = (np.arange(len(items)) * folds) // len(items)
    return fold_of


def _score(errors: list[float]) -> dict:
    e = np.asarray(errors, dtype=float)
    return {"mean_abs_err_px": round(float(e.mean()), 3),
            "median_abs_err_px": round(float(np.median(e)), 3),
            "within_3px_rate": round(float(np.mean(e <= WITHIN_PX)), 4)}


def _remember(skyline: DetectedSkyline, chosen: list) -> DetectedSkyline:
    chosen.append(skyline.method)
    return skyline


def _detect_error(item: IrHorizon, detector) -> float:
    try:
        skyline: DetectedSkyline = detector(item.image)
    except BadInputError:
        return float(item.image.shape[0])  # no skyline found: as bad as it gets
    return skyline_error_px(skyline.columns, skyline.rows, item.truth_x, item.truth_y)


def evaluate_ir_horizon(data_dir: str | Path, config: SkylineDetectConfig = SkylineDetectConfig(),
                        folds: int = FOLDS) -> dict:
    """Score the sea detector (cross-validated) and the thesis detector on the IR set.

    Returns
    -------
    dict with ``ir_horizon_mean_abs_err_px``, ``ir_horizon_within_3px_rate``,
    ``ir_horizon_median_abs_err_px`` (sea method, each image scored by a ranker not trained
    on it), the same three with the prefix ``ir_horizon_baseline_`` for the thesis method
    with an Otsu threshold and ``ir_horizon_auto_`` for ``method="auto"`` (with the fold's
    ranker; ``ir_horizon_auto_sea_fraction`` how often it chose the sea line), ``ir_horizon_n_images``, ``ir_horizon_folds``,
    ``ir_horizon_ms_per_image`` (sea method, 384 x 288) and ``ir_horizon_per_image``
    (list of {file, sea_err_px, baseline_err_px}).
    """
    items = load_ir_horizons(data_dir)
    features, errors = candidate_training_data(items, config.max_roll_deg)
    fold_of = time_folds(items, folds)
    sea_errors = np.zeros(len(items))
    auto_errors = np.zeros(len(items))
    auto_sea = np.zeros(len(items), bool)
    auto = SkylineDetectConfig(method="auto", threshold=config.threshold, max_roll_deg=config.max_roll_deg)
    seconds = 0.0
    for k in range(folds):
        train = np.flatnonzero(fold_of != k)
        ranker: HorizonRanker = fit_ranker([features[i] for i in train], [errors[i] for i in train])
        for i in np.flatnonzero(fold_of == k):
            start = time.perf_counter()
            sea_errors[i] = _detect_error(items[i], lambda im: sea_horizon(im, config, model=ranker))
            seconds += time.perf_counter() - start
            chosen = []
            auto_errors[i] = _detect_error(items[i], lambda im: _remember(
                detect_skyline(im, auto, model=ranker), chosen))
            auto_sea[i] = bool(chosen) and chosen[0] == "sea"
    thesis = SkylineDetectConfig(method="threshold", threshold=config.threshold)
    base_errors = [_detect_error(item, lambda im: threshold_skyline(im, thesis)) for item in items]
    sea, base = _score(sea_errors), _score(base_errors)
    result = {f"ir_horizon_{key}": value for key, value in sea.items()}
    result.update({f"ir_horizon_baseline_{key}": value for key, value in base.items()})
    result.update({f"ir_horizon_auto_{key}": value for key, value in _score(auto_errors).items()})
    result["ir_horizon_auto_sea_fraction"] = round(float(auto_sea.mean()), 4)
    result.update({
        "ir_horizon_n_images": len(items),
        "ir_horizon_folds": folds,
        "ir_horizon_ms_per_image": round(1000.0 * seconds / len(items), 2),
        "ir_horizon_per_image": [
            {"file": item.path.name, "sea_err_px": round(float(s), 3), "baseline_err_px": round(float(b), 3),
             "auto_err_px": round(float(a), 3)}
            for item, s, b, a in zip(items, sea_errors, base_errors, auto_errors)],
    })
    return result
