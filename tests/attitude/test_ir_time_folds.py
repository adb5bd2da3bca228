"""The infrared horizon evaluation splits its folds by time (issue 9, item 3): contiguous
blocks of the capture order, so that neighbouring frames of one sequence never sit on both
sides of a split (a random or interleaved split scores a learned ranker on near copies of
its training images)."""

from __future__ import annotations

from datetime import datetime

import numpy as np

from seacam.attitude.skyline.ir_eval import FOLDS, load_ir_horizons, time_folds


def test_folds_are_contiguous_blocks_of_capture_time(real_data):
    items = load_ir_horizons(real_data("ir-horizon"))
    taken = np.array([datetime.strptime(item.path.stem, "%Y-%m-%d-%H-%M-%S").timestamp() for item in items])
    fold_of = time_folds(items)
    assert set(fold_of) == set(range(FOLDS))
    sizes = np.bincount(fold_of)
    assert sizes.max() - sizes.min() <= 1
    # every fold's time span lies wholly before the next fold's
    for k in range(FOLDS - 1):
        assert taken[fold_of == k].max() < taken[fold_of == k + 1].min()
    # the jsonl order is not the capture order, so the split is not by index either
    assert not np.array_equal(fold_of, (np.arange(len(items)) * FOLDS) // len(items))


def test_auto_keeps_a_steep_horizon_its_fold_ranker_doubts(real_data):
    """2021-08-29-21-07-02 (roll ~12 deg) scored by the ranker of the other four time
    folds: probability 0.002, under the 0.01 that lets a sea line beat a thesis skyline
    lying below it (here 72 % of the width, on surf). Its contrast holds along the whole
    line (spread 0.67; a line cut through a terrain skyline: <= 0.27), so auto keeps it."""
    from seacam.attitude.skyline import SkylineDetectConfig, detect_skyline
    from seacam.attitude.skyline.ir_eval import candidate_training_data, skyline_error_px
    from seacam.attitude.skyline.ranker import fit_ranker

    items = load_ir_horizons(real_data("ir-horizon"))
    fold_of = time_folds(items)
    target = next(i for i, item in enumerate(items) if item.path.name == "2021-08-29-21-07-02.png")
    train = [i for i in range(len(items)) if fold_of[i] != fold_of[target]]
    features, errors = candidate_training_data([items[i] for i in train])
    ranker = fit_ranker(features, errors)
    item = items[target]
    skyline = detect_skyline(item.image, SkylineDetectConfig(method="auto"), model=ranker)
    line = detect_skyline(item.image, SkylineDetectConfig(method="sea"), model=ranker)
    assert line.quality < SkylineDetectConfig().auto_below_sea_probability
    assert line.contrast_spread >= SkylineDetectConfig().auto_edge_spread
    assert skyline.method == "sea"
    assert skyline_error_px(skyline.columns, skyline.rows, item.truth_x, item.truth_y) < 1.0
