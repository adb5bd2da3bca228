"""The sea-horizon detector on the real infrared horizons of ../shared/data/ir-horizon.

The ranker is learned from these images, so the test uses the ranker stored as ``even``
(trained on the even-numbered images only) and scores it on the odd-numbered ones, which
it has never seen. Floors are set just under what was measured (44 of 47 images within
3 px, mean 1.33 px), so a regression fails the test.
"""

from __future__ import annotations

import numpy as np
import pytest

from seacam.attitude.skyline import detect_skyline, threshold_skyline
from seacam.attitude.skyline.ir_eval import load_ir_horizons, skyline_error_px
from seacam.attitude.skyline.ranker import default_ranker, load_rankers
from seacam.attitude.skyline.sea import N_FEATURES, sea_horizon

HELD_OUT_WITHIN_3PX_FLOOR = 0.89   # measured 0.936 (44/47)
HELD_OUT_MEAN_ERR_CEILING_PX = 2.0  # measured 1.33 px
BASELINE_WITHIN_3PX_CEILING = 0.1   # the thesis method fails here (measured 0 of 47)


@pytest.fixture(scope="module")
def held_out(real_data):
    items = load_ir_horizons(real_data("ir-horizon"))
    assert len(items) == 94
    return items[1::2]


def test_stored_rankers():
    rankers = load_rankers()
    assert set(rankers) == {"all", "even"}
    assert all(r.weights.shape == (N_FEATURES,) for r in rankers.values())
    assert default_ranker() is rankers["all"]


def test_sea_method_on_held_out_real_infrared_horizons(held_out):
    ranker = load_rankers()["even"]
    errors = []
    for item in held_out:
        skyline = sea_horizon(item.image, model=ranker, where=str(item.path))
        assert skyline.columns.size == item.image.shape[1]
        errors.append(skyline_error_px(skyline.columns, skyline.rows, item.truth_x, item.truth_y))
    errors = np.asarray(errors)
    assert np.mean(errors <= 3.0) >= HELD_OUT_WITHIN_3PX_FLOOR
    assert errors.mean() <= HELD_OUT_MEAN_ERR_CEILING_PX


def test_thesis_method_fails_on_real_infrared_horizons(held_out):
    """Why the sea method exists: the first strong step from the top is a surf line."""
    errors = []
    for item in held_out:
        skyline = threshold_skyline(item.image)
        errors.append(skyline_error_px(skyline.columns, skyline.rows, item.truth_x, item.truth_y))
    assert np.mean(np.asarray(errors) <= 3.0) <= BASELINE_WITHIN_3PX_CEILING


def test_auto_does_as_well_as_the_sea_method_on_real_infrared_horizons(held_out):
    """The default method must not cost what the best single method gets right (issue 9,
    item 3): 44 of 47 within 3 px both (auto had 43: on 2021-08-29-20-57-20 the thesis
    skyline rose to the cloud tops over 66 % of the width, under which the sea line is the
    same edge under the same sky as where the two agree)."""
    ranker = load_rankers()["even"]
    auto, sea, methods = [], [], []
    for item in held_out:
        skyline = detect_skyline(item.image, model=ranker)
        methods.append(skyline.method)
        auto.append(skyline_error_px(skyline.columns, skyline.rows, item.truth_x, item.truth_y))
        line = sea_horizon(item.image, model=ranker)
        sea.append(skyline_error_px(line.columns, line.rows, item.truth_x, item.truth_y))
    assert np.sum(np.asarray(auto) <= 3.0) >= np.sum(np.asarray(sea) <= 3.0)
    assert methods.count("sea") >= 0.95 * len(methods)


def test_error_metric_interpolates_the_truth_polyline():
    truth_x, truth_y = np.array([0.0, 10.0]), np.array([5.0, 15.0])
    columns = np.arange(11.0)
    assert skyline_error_px(columns, columns + 5.0, truth_x, truth_y) == pytest.approx(0.0)
    assert skyline_error_px(columns, columns + 7.0, truth_x, truth_y) == pytest.approx(2.0)
