"""The sea-horizon ranker: logistic regression over candidate-line features.

A candidate line is labelled right when it lies within ``positive_px`` (2 px) of the true
horizon, mean over the image's columns. The weights are fitted by L2-regularised
maximum likelihood (scipy L-BFGS) on standardised features; they are stored in
``models/horizon_ranker.json``, written by ``scripts/train_horizon.py`` from the real
infrared horizons of ../shared/data/ir-horizon. Two rankers are stored: ``all`` (trained on
all 94 images, the default) and ``even`` (trained on the even-numbered images only, so the
odd-numbered ones are held out for tests).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np
from scipy.optimize import minimize

from seacam.errors import BadInputError

__all__ = ["HorizonRanker", "fit_ranker", "default_ranker", "load_rankers", "POSITIVE_PX"]

POSITIVE_PX = 2.0
WEIGHTS_FILE = "horizon_ranker.json"


@dataclass(frozen=True)
class HorizonRanker:
    """Logistic model p = sigmoid(((x - mean) / scale) . weights + bias).

    Attributes
    ----------
    mean, scale, weights : (F,) float64
    bias : float
    """

    mean: np.ndarray
    scale: np.ndarray
    weights: np.ndarray
    bias: float

    def logit(self, features: np.ndarray) -> np.ndarray:
        """Score (N,) of candidate features (N, F)."""
        features = np.asarray(features, dtype=np.float64)
        if features.ndim != 2 or features.shape[1] != self.weights.size:
            raise BadInputError("features", f"must have shape (N, {self.weights.size}), got {features.shape}")
        return ((features - self.mean) / self.scale) @ self.weights + self.bias

    def probability(self, features: np.ndarray) -> np.ndarray:
        """Probability (N,) that each candidate is the horizon."""
        return 1.0 / (1.0 + np.exp(-np.clip(self.logit(features), -50, 50)))

    def to_dict(self) -> dict:
        return {"mean": self.mean.tolist(), "scale": self.scale.tolist(),
                "weights": self.weights.tolist(), "bias": float(self.bias)}

    @classmethod
    def from_dict(cls, data: dict) -> "HorizonRanker":
        return cls(np.asarray(data["mean"], float), np.asarray(data["scale"], float),
                   np.asarray(data["weights"], float), float(data["bias"]))


def fit_ranker(features: list[np.ndarray], errors_px: list[np.ndarray], l2: float = 1.0,
               positive_px: float = POSITIVE_PX) -> HorizonRanker:
    """Fit the ranker to candidates of several images.

    Parameters
    ----------
    features : list of (N_i, F) arrays, one per training image
    errors_px : list of (N_i,) arrays, each candidate's mean distance to the true horizon
    l2 : float, the ridge penalty on the standardised weights
    positive_px : float, a candidate within this is labelled right
    """
    x = np.concatenate([np.asarray(f, float) for f in features])
    y = (np.concatenate([np.asarray(e, float) for e in errors_px]) <= positive_px).astype(float)
    mean = x.mean(0)
    scale = x.std(0) + 1e-9
    design = np.hstack([(x - mean) / scale, np.ones((x.shape[0], 1))])

    def loss(w):
        t = design @ w
        value = np.sum(np.logaddexp(0.0, t) - y * t) + l2 * np.sum(w[:-1] ** 2)
        grad = design.T @ (1.0 / (1.0 + np.exp(-t)) - y)
        grad[:-1] += 2.0 * l2 * w[:-1]
        return value, grad

    w = minimize(loss, np.zeros(design.shape[1]), jac=True, method="L-BFGS-B").x
    return HorizonRanker(mean, scale, w[:-1], float(w[-1]))


@lru_cache(maxsize=1)
def load_rankers() -> dict[str, HorizonRanker]:
    """The stored rankers by name (``all``, ``even``)."""
    text = (resources.files("seacam.attitude.skyline") / "models" / WEIGHTS_FILE).read_text()
    data = json.loads(text)
    return {name: HorizonRanker.from_dict(value) for name, value in data["rankers"].items()}


def default_ranker() -> HorizonRanker:
    """The ranker trained on all the real infrared horizons."""
    return load_rankers()["all"]
