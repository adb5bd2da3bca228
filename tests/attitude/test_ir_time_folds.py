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
