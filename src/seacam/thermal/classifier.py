"""The CNN of thesis figure 6.10 and its training (6.3): conv 30@5x5, max-pool 2, conv
15@3x3, max-pool 2, flatten (+ the observed area), dense 128 and 50 with ReLU and dropout,
softmax over the dataset's classes; validation split 0.18 with early stopping (patience 50,
at most 500 epochs, 6.3.4), k-fold cross-validation repeated (6.3.3), temperature scaling
on the validation split for calibrated probabilities, and ONNX export for on-board
computers (run with onnxruntime).

Inputs: each chip minus its own median (the sea's level drifts between frames and
flights, thesis 6.2: the same object took 97 to 110 in one sequence), divided by the
training set's spread; the area as log(m^2), standardised. Training augments with the
eight flips and quarter turns (a near-nadir view has no up) and may average the logits
over the same eight views at test time. Everything seeded, one
thread, deterministic algorithms: the same seed gives the same model on any CPU run.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import warnings
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from seacam.errors import BadInputError
from seacam.io.atomic import atomic_write_bytes, atomic_write_text
from seacam.io.jsonfile import dumps_json

__all__ = ["TrainSettings", "Classifier", "train", "cross_validate", "evaluate", "save_model", "load_model",
           "export_onnx", "OnnxClassifier", "expected_calibration_error", "fold_indices"]


@dataclass(frozen=True)
class TrainSettings:
    """``use_area`` the observed area as an input; ``bits`` 8 or 16; ``dropout`` (0.2 or
    0.5 in the thesis); ``val_split`` 0.18; ``patience`` epochs without a better
    validation loss; ``max_epochs``; ``batch_size``; ``learning_rate`` (Adam);
    ``augment`` flips and quarter turns; ``jitter``: also a small random scale (0.9-1.1),
    shift (1 px), contrast (0.8-1.25x) and observed area (10 %), the errors of another
    camera, altitude and day; ``chip_scale``: "dataset" divides every chip by the training
    set's spread, "chip" each by its own peak contrast (the shape counts, not how warm the
    object was: absolute temperature is a simulator's constant per class, not a real
    object's); ``average_views``: the logits of each chip averaged over its eight flips and
    quarter turns at test time (the views training was augmented with; one orientation's
    accident no longer decides; eight network passes a chip, so off by default for the live
    pipeline); ``class_weight``: "none", or "balanced" to weight each
    class's loss by the inverse of its share of the training split (a rare class is not
    traded away for the common ones); ``lr_patience``: 0 keeps the learning rate, else it
    is multiplied by ``lr_factor`` after that many epochs without a better validation loss
    (and again after as many more): Adam's steps shrink where the loss has stopped falling,
    so training settles in fewer epochs than at one rate; ``seed``."""

    use_area: bool = True
    bits: int = 8
    dropout: float = 0.5
    val_split: float = 0.18
    patience: int = 50
    max_epochs: int = 500
    batch_size: int = 64
    learning_rate: float = 1e-3
    augment: bool = True
    jitter: bool = False
    chip_scale: str = "dataset"
    average_views: bool = False
    class_weight: str = "none"
    lr_patience: int = 0
    lr_factor: float = 0.3
    seed: int = 0

    def __post_init__(self):
        if self.bits not in (8, 16):
            raise BadInputError("--bits", f"must be 8 or 16, got {self.bits}")
        if not 0.0 <= self.dropout < 1.0:
            raise BadInputError("--dropout", f"must be in [0, 1), got {self.dropout}")
        if not 0.0 < self.val_split < 0.5:
            raise BadInputError("--val-split", f"must be in (0, 0.5), got {self.val_split}")
        if self.chip_scale not in ("dataset", "chip"):
            raise BadInputError("--chip-scale", f"must be 'dataset' or 'chip', got {self.chip_scale!r}")
        if self.class_weight not in ("none", "balanced"):
            raise BadInputError("--class-weight", f"must be 'none' or 'balanced', got {self.class_weight!r}")
        if self.lr_patience < 0 or not 0.0 < self.lr_factor < 1.0:
            raise BadInputError("--lr-patience", f"must be >= 0 with a factor in (0, 1), got {self.lr_patience}, "
                                f"{self.lr_factor}")
        if self.patience < 1 or self.max_epochs < 1:
            raise BadInputError("--patience", "patience and max epochs must be >= 1")


def _net(classes: int, input_px: int, use_area: bool, dropout: float):
    import torch
    from torch import nn

    class ThermalNet(nn.Module):
        """Figure 6.10."""

        def __init__(self):
            super().__init__()
            # max-pool before ReLU: the same function (both are monotone, max(relu) =
            # relu(max)) with the ReLU on a quarter of the values; the weights keep their names
            self.features = nn.Sequential(nn.Conv2d(1, 30, 5), nn.MaxPool2d(2), nn.ReLU(),
                                          nn.Conv2d(30, 15, 3), nn.MaxPool2d(2), nn.ReLU(), nn.Flatten())
            side = ((input_px - 4) // 2 - 2) // 2
            self.head = nn.Sequential(nn.Linear(15 * side * side + int(use_area), 128), nn.ReLU(), nn.Dropout(dropout),
                                      nn.Linear(128, 50), nn.ReLU(), nn.Dropout(dropout), nn.Linear(50, classes))

        def forward(self, chips, area):
            # channels-last: OpenCV-like (N, H, W, C) memory, where oneDNN's CPU convolutions
            # and pooling run about twice as fast for these 1- and 30-channel layers
            flat = self.features(chips.contiguous(memory_format=torch.channels_last))
            if use_area:
                flat = torch.cat([flat, area], dim=1)
            return self.head(flat)

    return ThermalNet().to(memory_format=torch.channels_last)


def _views(x):
    """The eight flips and quarter turns of a batch (N, 1, S, S), stacked: (8 N, 1, S, S)."""
    import torch

    turns = [torch.rot90(x, k, (2, 3)) for k in range(4)]
    return torch.cat(turns + [torch.flip(t, (3,)) for t in turns])


def _forward(net, chips, area, average_views: bool):
    """The network's logits, with ``average_views`` the mean over the eight views."""
    if not average_views:
        return net(chips, area)
    n = chips.shape[0]
    logits = net(_views(chips), area.repeat(8, 1))
    return logits.reshape(8, n, -1).mean(dim=0)


@contextlib.contextmanager
def _deterministic(seed: int):
    """Seeded, deterministic, one thread; the torch settings are restored after."""
    import torch

    threads, deterministic = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    torch.manual_seed(seed)
    try:
        yield np.random.default_rng(seed)
    finally:
        torch.set_num_threads(threads)
        torch.use_deterministic_algorithms(deterministic)


@dataclass
class Classifier:
    """A trained network with what it needs to take raw chips: ``classes``, ``input_px``,
    ``settings``, the input ``scale`` (chip spread), the area's log mean and std, the
    calibration ``temperature`` and a training ``summary``."""

    net: object
    classes: list[str]
    input_px: int
    settings: TrainSettings
    scale: float
    area_mean: float
    area_std: float
    temperature: float = 1.0
    summary: dict | None = None

    def inputs(self, chips: np.ndarray, areas_m2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw chips (N, S, S) and areas (N,) -> network inputs (N, 1, S, S), (N, 1) float32."""
        chips = np.asarray(chips, np.float32)
        if chips.ndim != 3 or chips.shape[1:] != (self.input_px, self.input_px):
            raise BadInputError("chips", f"must be (N, {self.input_px}, {self.input_px}), got {chips.shape}")
        centred = chips - np.median(chips.reshape(len(chips), -1), axis=1)[:, None, None]
        if self.settings.chip_scale == "chip":
            peak = np.abs(centred).reshape(len(chips), -1).max(axis=1)
            centred = centred / np.maximum(peak, self.scale * 1e-3)[:, None, None]
        else:
            centred = centred / self.scale
        area = (np.log(np.maximum(np.asarray(areas_m2, float), 1e-4)) - self.area_mean) / self.area_std
        return centred[:, None].astype(np.float32), area[:, None].astype(np.float32)

    def logits(self, chips: np.ndarray, areas_m2: np.ndarray) -> np.ndarray:
        import torch

        x, a = self.inputs(chips, areas_m2)
        self.net.eval()
        with torch.no_grad():
            return _forward(self.net, torch.from_numpy(x), torch.from_numpy(a), self.settings.average_views).numpy()

    def probabilities(self, chips: np.ndarray, areas_m2: np.ndarray) -> np.ndarray:
        """Calibrated class probabilities (N, classes)."""
        return _softmax(self.logits(chips, areas_m2) / self.temperature)

    def record(self) -> dict:
        return {"classes": self.classes, "input_px": self.input_px, "settings": asdict(self.settings),
                "scale": self.scale, "area_mean": self.area_mean, "area_std": self.area_std,
                "temperature": self.temperature, "summary": self.summary}


def _softmax(logits: np.ndarray) -> np.ndarray:
    z = logits - logits.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


def _split(labels: np.ndarray, fraction: float, rng) -> tuple[np.ndarray, np.ndarray]:
    """Stratified (train, validation) indices."""
    train, val = [], []
    for c in np.unique(labels):
        members = rng.permutation(np.flatnonzero(labels == c))
        n = int(round(fraction * len(members))) if len(members) > 1 else 0
        val += list(members[:n])
        train += list(members[n:])
    return np.array(sorted(train)), np.array(sorted(val))


def _augment(x, rng, jitter: bool = False):
    """A batch (N, 1, S, S) turned by a random quarter turn and flip; with ``jitter`` each
    chip also scaled (0.9-1.1), shifted (up to 1 px) and its contrast scaled (0.8-1.25)."""
    import cv2

    k = int(rng.integers(4))
    x = np.rot90(x, k, axes=(2, 3))
    if rng.integers(2):
        x = x[:, :, :, ::-1]
    x = np.ascontiguousarray(x)
    if jitter:
        side = x.shape[-1]
        for i in range(len(x)):
            scale = rng.uniform(0.9, 1.1)
            shift = rng.uniform(-1.0, 1.0, 2)
            m = np.array([[scale, 0.0, (1 - scale) * (side - 1) / 2 + shift[0]],
                          [0.0, scale, (1 - scale) * (side - 1) / 2 + shift[1]]])
            x[i, 0] = cv2.warpAffine(x[i, 0], m, (side, side), flags=cv2.INTER_LINEAR,
                                     borderMode=cv2.BORDER_REPLICATE) * math.exp(rng.uniform(-0.22, 0.22))
    return x


def train(chips: np.ndarray, areas_m2: np.ndarray, labels: np.ndarray, classes: list[str],
          settings: TrainSettings = TrainSettings()) -> Classifier:
    """Train one network on raw chips (N, S, S), areas (N,) and label indices (N,); a
    stratified ``val_split`` is held out for early stopping and temperature scaling."""
    import torch
    from torch import nn

    labels = np.asarray(labels, int)
    if len(labels) < 4 or len(np.unique(labels)) < 2:
        raise BadInputError("DATASET", "needs at least 4 chips of at least 2 classes to train")
    with _deterministic(settings.seed) as rng:
        train_i, val_i = _split(labels, settings.val_split, rng)
        if len(val_i) == 0:
            raise BadInputError("DATASET", "too small for a validation split")
        raw = np.asarray(chips, np.float32)
        centred = raw - np.median(raw.reshape(len(raw), -1), axis=1)[:, None, None]
        scale = float(np.std(centred[train_i])) or 1.0
        log_area = np.log(np.maximum(np.asarray(areas_m2, float), 1e-4))
        model = Classifier(_net(len(classes), raw.shape[1], settings.use_area, settings.dropout), list(classes),
                           raw.shape[1], settings, scale, float(log_area[train_i].mean()),
                           float(log_area[train_i].std()) or 1.0)
        x, a = model.inputs(raw, areas_m2)
        y = torch.from_numpy(labels)
        net = model.net
        optimiser = torch.optim.Adam(net.parameters(), lr=settings.learning_rate)
        weight = None
        if settings.class_weight == "balanced":  # n / (k n_c) over the classes the training split has
            counts = np.bincount(labels[train_i], minlength=len(classes)).astype(float)
            present = counts > 0
            weight = np.where(present, counts.sum() / (present.sum() * np.maximum(counts, 1.0)), 0.0)
            weight = torch.tensor(weight, dtype=torch.float32)
        loss_of = nn.CrossEntropyLoss(weight=weight)

        xv, av = torch.from_numpy(x[val_i]), torch.from_numpy(a[val_i])
        best, best_state, best_epoch, epoch, last_cut = math.inf, None, 0, 0, 0
        learning_rate = settings.learning_rate
        for epoch in range(settings.max_epochs):
            net.train()
            order = rng.permutation(train_i)
            for start in range(0, len(order), settings.batch_size):
                batch = order[start:start + settings.batch_size]
                xb = _augment(x[batch], rng, settings.jitter) if settings.augment else x[batch]
                ab = a[batch]
                if settings.jitter:  # 10 % on the observed area
                    ab = ab + (rng.normal(0.0, 0.1, ab.shape) / model.area_std).astype(np.float32)
                optimiser.zero_grad()
                loss = loss_of(net(torch.from_numpy(xb), torch.from_numpy(ab)), y[batch])
                loss.backward()
                optimiser.step()
            net.eval()
            with torch.no_grad():
                val_loss = float(loss_of(net(xv, av), y[val_i]))
            if val_loss < best - 1e-6:
                best, best_epoch = val_loss, epoch
                best_state = {k: v.clone() for k, v in net.state_dict().items()}
            elif epoch - best_epoch >= settings.patience:
                break
            elif settings.lr_patience and epoch - max(best_epoch, last_cut) >= settings.lr_patience:
                learning_rate *= settings.lr_factor
                last_cut = epoch
                for group in optimiser.param_groups:
                    group["lr"] = learning_rate
        net.load_state_dict(best_state)
        model.temperature = _fit_temperature(model.logits(raw[val_i], np.asarray(areas_m2)[val_i]), labels[val_i])
        val_p = model.probabilities(raw[val_i], np.asarray(areas_m2)[val_i])
        model.summary = {"epochs": epoch + 1, "best_epoch": best_epoch + 1, "val_loss": best, "final_learning_rate": learning_rate,
                         "val_accuracy": float(np.mean(val_p.argmax(axis=1) == labels[val_i])),
                         "train_count": int(len(train_i)), "val_count": int(len(val_i))}
    return model


def _fit_temperature(logits: np.ndarray, labels: np.ndarray) -> float:
    """The temperature T minimising the validation NLL of softmax(logits / T)."""
    from scipy.optimize import minimize_scalar

    def nll(log_t):
        p = _softmax(logits / math.exp(log_t))
        return -float(np.mean(np.log(np.maximum(p[np.arange(len(labels)), labels], 1e-12))))

    return float(math.exp(minimize_scalar(nll, bounds=(-3.0, 3.0), method="bounded").x))


def expected_calibration_error(probabilities: np.ndarray, labels: np.ndarray, bins: int = 15) -> float:
    """ECE: the mean |accuracy - confidence| over equal-width confidence bins, weighted by
    the bins' counts (Guo et al. 2017)."""
    confidence = probabilities.max(axis=1)
    correct = probabilities.argmax(axis=1) == np.asarray(labels)
    edges = np.linspace(0.0, 1.0, bins + 1)
    which = np.clip(np.digitize(confidence, edges[1:-1]), 0, bins - 1)
    total = 0.0
    for b in range(bins):
        members = which == b
        if members.any():
            total += members.mean() * abs(correct[members].mean() - confidence[members].mean())
    return float(total)


def evaluate(model, chips: np.ndarray, areas_m2: np.ndarray, labels: np.ndarray) -> dict:
    """Accuracy, per-class recall, confusion matrix (rows true, columns predicted) and ECE
    of a model (anything with ``probabilities`` and ``classes``) on labelled chips."""
    labels = np.asarray(labels, int)
    p = model.probabilities(chips, areas_m2)
    predicted = p.argmax(axis=1)
    n = len(model.classes)
    confusion = np.zeros((n, n), int)
    np.add.at(confusion, (labels, predicted), 1)
    recall = {c: (float(confusion[i, i] / confusion[i].sum()) if confusion[i].sum() else None)
              for i, c in enumerate(model.classes)}
    return {"count": int(len(labels)), "accuracy": float(np.mean(predicted == labels)), "recall": recall,
            "confusion": confusion.tolist(), "classes": list(model.classes),
            "ece": expected_calibration_error(p, labels)}


def fold_indices(groups, folds: int, seed: int) -> list[np.ndarray]:
    """k test folds of about equal size; the chips of one group (a frame) share a fold."""
    groups = np.asarray(groups, dtype=object)
    unique = np.array(sorted(set(groups.tolist())), dtype=object)
    if len(unique) < folds:
        raise BadInputError("--folds", f"{folds} folds need at least as many frames, the dataset has {len(unique)}")
    order = np.random.default_rng(seed).permutation(len(unique))
    fold_of = {unique[g]: i % folds for i, g in enumerate(order)}
    which = np.array([fold_of[g] for g in groups])
    return [np.flatnonzero(which == k) for k in range(folds)]


def cross_validate(chips, areas_m2, labels, classes, groups, settings: TrainSettings = TrainSettings(),
                   folds: int = 5, runs: int = 10, progress=None) -> dict:
    """k-fold cross-validation repeated ``runs`` times (6.3.3, 6.4): each run its own fold
    split and seeds. Returns the accuracies per run (mean over folds), their mean and
    standard deviation, the models' mean accuracy on their own validation splits (to
    choose settings by, never the test folds), each fold's accuracy and its model's best and
    last epoch, the summed confusion matrix, per-class recall and the ECE of the calibrated
    test probabilities."""
    labels = np.asarray(labels, int)
    n = len(classes)
    confusion = np.zeros((n, n), int)
    run_accuracy, probabilities, truths, val_accuracy, epochs, every_fold = [], [], [], [], [], []
    for run in range(runs):
        fold_accuracy = []
        for k, test in enumerate(fold_indices(groups, folds, settings.seed + 1000 * run)):
            train_i = np.setdiff1d(np.arange(len(labels)), test)
            model = train(chips[train_i], areas_m2[train_i], labels[train_i], classes,
                          replace(settings, seed=settings.seed + 1000 * run + k))
            result = evaluate(model, chips[test], areas_m2[test], labels[test])
            confusion += np.array(result["confusion"])
            fold_accuracy.append(result["accuracy"])
            val_accuracy.append(model.summary["val_accuracy"])
            epochs.append((model.summary["best_epoch"], model.summary["epochs"]))
            probabilities.append(model.probabilities(chips[test], areas_m2[test]))
            truths.append(labels[test])
            if progress is not None:
                progress(run, k, result["accuracy"])
        run_accuracy.append(float(np.mean(fold_accuracy)))
        every_fold += fold_accuracy
    recall = {c: (float(confusion[i, i] / confusion[i].sum()) if confusion[i].sum() else None)
              for i, c in enumerate(classes)}
    return {"folds": folds, "runs": runs, "accuracy_runs": run_accuracy,
            "val_accuracy_mean": float(np.mean(val_accuracy)),
            "fold_accuracy": every_fold, "best_epochs": [b for b, _ in epochs], "epochs": [e for _, e in epochs],
            "accuracy_mean": float(np.mean(run_accuracy)), "accuracy_std": float(np.std(run_accuracy)),
            "confusion": confusion.tolist(), "classes": list(classes), "recall": recall,
            "ece": expected_calibration_error(np.concatenate(probabilities), np.concatenate(truths)),
            "settings": asdict(settings)}


def save_model(model: Classifier, folder: Path, onnx: bool = True) -> None:
    """``model.pt`` (weights), ``model.json`` (classes, settings, input scaling,
    temperature) and, with ``onnx``, ``model.onnx`` (calibrated probabilities)."""
    import io

    import torch

    folder = Path(folder)
    buffer = io.BytesIO()
    torch.save(model.net.state_dict(), buffer)
    atomic_write_bytes(folder / "model.pt", buffer.getvalue())
    atomic_write_text(folder / "model.json", dumps_json(model.record()))
    if onnx:
        export_onnx(model, folder / "model.onnx")


def load_model(folder: Path) -> Classifier:
    """A model folder written by :func:`save_model`; errors name the folder."""
    import torch

    folder = Path(folder)
    try:
        record = json.loads((folder / "model.json").read_text())
        # a model saved before the view averaging existed was calibrated without it
        settings = TrainSettings(**{"average_views": False, **record["settings"]})
        net = _net(len(record["classes"]), record["input_px"], settings.use_area, settings.dropout)
        net.load_state_dict(torch.load(folder / "model.pt", weights_only=True))
    except (OSError, ValueError, KeyError, TypeError, RuntimeError) as error:
        raise BadInputError("--model", f"not a readable thermal model folder ({error})", str(folder)) from None
    net.eval()
    return Classifier(net, record["classes"], record["input_px"], settings, record["scale"], record["area_mean"],
                      record["area_std"], record["temperature"], record.get("summary"))


def export_onnx(model: Classifier, path: Path) -> None:
    """The network with its temperature and softmax as ONNX (inputs ``chips`` (N, 1, S, S)
    and ``area`` (N, 1), the prepared inputs of :meth:`Classifier.inputs`; output
    ``probabilities``)."""
    import io

    import torch

    class Calibrated(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.net = model.net

        def forward(self, chips, area):
            return torch.softmax(_forward(self.net, chips, area, model.settings.average_views) / model.temperature,
                                 dim=1)

    s = model.input_px
    buffer = io.BytesIO()
    model.net.eval()
    # torch.export's exporter (onnxscript), the supported one: the TorchScript exporter is
    # deprecated since torch 2.9 and "will be removed"; its notes on operators this network
    # does not use (torchvision's) are kept off the user's terminal
    quiet = logging.getLogger("torch.onnx")
    level = quiet.level
    quiet.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            n = torch.export.Dim("n", min=1)
            program = torch.onnx.export(Calibrated().eval(), (torch.zeros(2, 1, s, s), torch.zeros(2, 1)),
                                        input_names=["chips", "area"], output_names=["probabilities"],
                                        dynamo=True, dynamic_shapes={"chips": {0: n}, "area": {0: n}},
                                        verbose=False)
            program.save(buffer)
    finally:
        quiet.setLevel(level)
    atomic_write_bytes(path, buffer.getvalue())


class OnnxClassifier:
    """A model folder's ``model.onnx`` run with onnxruntime (one thread): the on-board
    computer's classifier, with the same ``probabilities`` as :class:`Classifier`."""

    def __init__(self, folder: Path):
        import onnxruntime

        self.model = load_model(folder)  # for the input scaling and classes
        self.classes = self.model.classes
        self.settings = self.model.settings
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        self.session = onnxruntime.InferenceSession(str(Path(folder) / "model.onnx"), options,
                                                    providers=["CPUExecutionProvider"])

    def probabilities(self, chips: np.ndarray, areas_m2: np.ndarray) -> np.ndarray:
        x, a = self.model.inputs(chips, areas_m2)
        feeds = {"chips": x, "area": a}  # a model without the area has no area input
        names = [i.name for i in self.session.get_inputs()]
        return self.session.run(["probabilities"], {n: feeds[n] for n in names})[0]
