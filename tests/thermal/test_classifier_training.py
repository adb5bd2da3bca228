"""Training and test-time options of the classifier: the eight-view average is exactly
invariant to the chip's flips and quarter turns (and survives the ONNX export), and the
balanced class weight moves a constant input's answer from the class prior to even odds, and
the learning rate falls where the validation loss stops falling."""

import numpy as np

from seacam.thermal.classifier import OnnxClassifier, TrainSettings, save_model, train

QUICK = TrainSettings(max_epochs=6, patience=6, batch_size=16, seed=3)


def _dihedral(chips):
    """Each of the seven other flips and quarter turns of a batch (N, S, S)."""
    turns = [np.rot90(chips, k, axes=(1, 2)) for k in range(4)]
    return [np.ascontiguousarray(t) for t in turns[1:] + [t[:, :, ::-1] for t in turns]]


def test_averaged_views_do_not_depend_on_the_chips_orientation(tiny_dataset, tmp_path):
    chips, areas, labels, classes = tiny_dataset
    # an off-centre, asymmetric blob: a single view's answer depends on where it points
    chips = chips.copy()
    chips[:, 2:6, 3:5] = 200
    averaged = train(chips, areas, labels, classes, TrainSettings(**{**QUICK.__dict__, "average_views": True}))
    single = train(chips, areas, labels, classes, QUICK)
    base_a, base_s = averaged.logits(chips, areas), single.logits(chips, areas)
    spread_single = max(np.abs(single.logits(v, areas) - base_s).max() for v in _dihedral(chips))
    spread_averaged = max(np.abs(averaged.logits(v, areas) - base_a).max() for v in _dihedral(chips))
    assert spread_single > 1e-2  # one view: turning the chip changes the logits
    assert spread_averaged < 1e-4  # the eight views' mean: the same set of views, float rounding only
    save_model(averaged, tmp_path / "m")
    onnx = OnnxClassifier(tmp_path / "m")
    assert np.max(np.abs(onnx.probabilities(chips, areas) - averaged.probabilities(chips, areas))) < 1e-4


def test_balanced_class_weight_gives_a_constant_input_even_odds():
    # 48 of one class, 16 of the other, every chip and area the same: the network can only
    # learn a prior. Plain cross-entropy's optimum is the class shares, logit gap
    # ln(48 / 16) = 1.10; weighting each class by 1 / its share makes the optimum 1:1, gap 0
    chips = np.full((64, 24, 24), 100, np.uint8)  # nothing to tell the chips apart by, nothing to memorise
    areas = np.ones(64)
    labels = np.array([0] * 48 + [1] * 16)
    settings = TrainSettings(max_epochs=60, patience=60, batch_size=16, seed=2, dropout=0.0, augment=False)
    gaps = {}
    for weight in ("none", "balanced"):
        model = train(chips, areas, labels, ["common", "rare"], TrainSettings(**{**settings.__dict__,
                                                                                "class_weight": weight}))
        logits = model.logits(chips[:1], areas[:1])[0]
        gaps[weight] = float(logits[0] - logits[1])
    assert abs(gaps["none"] - np.log(3.0)) < 0.35
    assert abs(gaps["balanced"]) < 0.35


def test_learning_rate_falls_on_a_plateau_and_training_still_reaches_the_optimum():
    # the constant input of the test above, 48 : 16: nothing to learn but the class shares,
    # so the validation loss soon stops falling; the rate is cut by 0.3 each time it has
    # not improved for 2 epochs. The best loss is still the entropy of the shares (the
    # validation split is stratified: 9 : 3), the optimum of cross-entropy
    chips = np.full((64, 24, 24), 100, np.uint8)
    areas = np.ones(64)
    labels = np.array([0] * 48 + [1] * 16)
    base = dict(max_epochs=15, patience=15, batch_size=16, seed=2, dropout=0.0, augment=False, learning_rate=0.02)
    entropy = -(0.75 * np.log(0.75) + 0.25 * np.log(0.25))
    for lr_patience in (0, 2):
        model = train(chips, areas, labels, ["common", "rare"], TrainSettings(**base, lr_patience=lr_patience))
        assert abs(model.summary["val_loss"] - entropy) < 0.01
        rate = model.summary["final_learning_rate"]
        assert rate == 0.02 if lr_patience == 0 else rate < 0.02 * 0.3  # cut at least twice on the plateau
