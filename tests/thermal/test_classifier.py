"""The CNN of figure 6.10: trains in seconds, reloads identically, exports to ONNX."""

from dataclasses import replace

import numpy as np
import pytest

from seacam.thermal.classifier import (OnnxClassifier, TrainSettings, cross_validate, evaluate,
                                       expected_calibration_error, load_model, save_model, train)

QUICK = TrainSettings(max_epochs=40, patience=10, batch_size=16, seed=1)


def test_tiny_dataset_trains_end_to_end_and_reloads(tiny_dataset, tmp_path):
    chips, areas, labels, classes = tiny_dataset
    model = train(chips, areas, labels, classes, QUICK)
    assert evaluate(model, chips, areas, labels)["accuracy"] >= 0.9
    save_model(model, tmp_path / "m")
    again = load_model(tmp_path / "m")
    assert np.array_equal(again.probabilities(chips, areas), model.probabilities(chips, areas))
    assert again.classes == classes and again.temperature == model.temperature
    onnx = OnnxClassifier(tmp_path / "m")
    assert np.max(np.abs(onnx.probabilities(chips, areas) - model.probabilities(chips, areas))) < 1e-4


def test_training_is_reproducible_and_the_area_input_is_optional(tiny_dataset):
    chips, areas, labels, classes = tiny_dataset
    settings = TrainSettings(max_epochs=5, patience=5, batch_size=16, seed=4, use_area=False)
    a = train(chips, areas, labels, classes, settings)
    b = train(chips, areas, labels, classes, settings)
    assert np.array_equal(a.logits(chips, areas), b.logits(chips, areas))
    # without the area input the area cannot change the answer
    assert np.array_equal(a.logits(chips, areas), a.logits(chips, areas * 100))


def test_cross_validation_reports_mean_std_and_confusion(tiny_dataset):
    chips, areas, labels, classes = tiny_dataset
    groups = [f"frame{i // 3}" for i in range(len(labels))]
    result = cross_validate(chips, areas, labels, classes, groups, TrainSettings(max_epochs=8, patience=4, seed=2),
                            folds=3, runs=2)
    assert len(result["accuracy_runs"]) == 2
    assert np.sum(result["confusion"]) == 2 * len(labels)  # every chip tested once per run
    assert result["accuracy_std"] >= 0.0 and 0.0 <= result["ece"] <= 1.0


def test_expected_calibration_error_of_known_cases():
    labels = np.array([0, 0, 1, 1])
    sure_and_right = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0]])
    assert expected_calibration_error(sure_and_right, labels) == 0.0
    # 80% confident, right 3 of 4 times: |0.75 - 0.8| = 0.05
    p = np.array([[0.8, 0.2], [0.8, 0.2], [0.2, 0.8], [0.8, 0.2]])
    assert abs(expected_calibration_error(p, labels) - 0.05) < 1e-12


def test_per_chip_scaling_sees_the_shape_not_the_brightness(tiny_dataset):
    chips, areas, labels, classes = tiny_dataset
    settings = TrainSettings(max_epochs=3, patience=3, batch_size=16, seed=2, chip_scale="chip")
    model = train(chips, areas, labels, classes, settings)
    median = np.median(chips.reshape(len(chips), -1), axis=1)[:, None, None]
    dimmer = np.round(median + (chips - median.astype(float)) * 0.5).astype(np.uint8)  # half the contrast
    x, _ = model.inputs(chips, areas)
    y, _ = model.inputs(dimmer, areas)
    assert np.abs(x).max(axis=(1, 2, 3)) == pytest.approx(1.0)  # each chip's peak contrast is 1
    assert np.abs(x - y).max() < 0.05  # only the rounding of the dimmer chips differs
    whole = train(chips, areas, labels, classes, replace(settings, chip_scale="dataset"))
    assert np.abs(whole.inputs(chips, areas)[0] - 2 * whole.inputs(dimmer, areas)[0]).max() < 0.1  # rounding: 1 level


def test_jitter_moves_and_rescales_a_chip_a_little():
    from seacam.thermal.classifier import _augment

    chip = np.zeros((1, 1, 32, 32), np.float32)
    chip[0, 0, 14:18, 13:19] = 1.0
    plain = _augment(chip.copy(), np.random.default_rng(5))
    moved = [_augment(chip.copy(), np.random.default_rng(5), jitter=True) for _ in range(1)][0]
    assert not np.allclose(plain, moved)
    v, u = np.mgrid[0:32, 0:32]
    for image in (plain[0, 0], moved[0, 0]):
        weight = image / image.sum()
        assert abs((weight * u).sum() - 15.5) < 1.5 and abs((weight * v).sum() - 15.5) < 1.5
    assert 0.8 * 0.8 < moved.sum() / plain.sum() < 1.25 * 1.25  # contrast and area change by at most so much
