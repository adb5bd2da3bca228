"""Train the sea-horizon ranker on the real infrared horizons and store its weights.

    .venv/bin/python scripts/train_horizon.py [--data $SEACAM_DATA/ir-horizon]

Deterministic (no randomness: the candidates and the L-BFGS fit are deterministic).
Writes src/seacam/attitude/skyline/models/horizon_ranker.json with two rankers: ``all`` (every
image) and ``even`` (even-numbered images in horizon_truth.jsonl order only; the odd ones
stay held out for tests/attitude/test_horizon_ir.py). Prints the 5-fold cross-validated
candidate-selection rate for reference (the full evaluation is benchmarks/horizon.py).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from seacam.attitude.skyline.ir_eval import FOLDS, candidate_training_data, load_ir_horizons
from seacam.attitude.skyline.ranker import POSITIVE_PX, WEIGHTS_FILE, fit_ranker
from seacam.attitude.skyline.sea import N_FEATURES
from seacam.io.data import data_dir

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=data_dir() / "ir-horizon")
    parser.add_argument("--l2", type=float, default=1.0)
    args = parser.parse_args()
    items = load_ir_horizons(args.data)
    features, errors = candidate_training_data(items)
    n = len(items)
    fold = np.arange(n) % FOLDS
    chosen = np.zeros(n)
    for k in range(FOLDS):
        train = np.flatnonzero(fold != k)
        ranker = fit_ranker([features[i] for i in train], [errors[i] for i in train], args.l2)
        for i in np.flatnonzero(fold == k):
            chosen[i] = errors[i][int(np.argmax(ranker.logit(features[i])))]
    oracle = np.array([e.min() for e in errors])
    print(f"{n} images, {np.mean([len(e) for e in errors]):.1f} candidates each")
    print(f"best candidate within 3 px (oracle): {np.mean(oracle <= 3):.3f}")
    print(f"{FOLDS}-fold CV chosen line within 3 px: {np.mean(chosen <= 3):.3f}, "
          f"mean {chosen.mean():.2f} px")
    even = np.arange(0, n, 2)
    rankers = {
        "all": fit_ranker(features, errors, args.l2),
        "even": fit_ranker([features[i] for i in even], [errors[i] for i in even], args.l2),
    }
    out = ROOT / "src" / "seacam" / "attitude" / "skyline" / "models" / WEIGHTS_FILE
    payload = {
        "about": "seacam sea-horizon ranker (logistic regression over candidate-line features); "
                 "written by scripts/train_horizon.py",
        "training_data": "InfML-HDD test set via ../shared/data/ir-horizon (MIT)",
        "n_images": n, "n_features": N_FEATURES, "positive_px": POSITIVE_PX, "l2": args.l2,
        "rankers": {name: r.to_dict() for name, r in rankers.items()},
    }
    out.write_text(json.dumps(payload, indent=1) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
