"""Camera roll, pitch and yaw from the skyline and a Digital Surface Model (thesis ch. 3).

The pieces, in the order the estimate uses them:

- DSMs and skyline elements (3.2.1) live in :mod:`seacam.terrain` (shared with the
  simulator): ``read_dsm``, ``downsample``, ``generate_dsm``, ``skyline_elements``,
  ``SkylineConfig``, ``SkylineElements``, ``SkylineElementsCache``;
- the skyline in the image (3.2.2, :mod:`.skyline`): ``detect_skyline``,
  ``read_skyline_csv``, ``DetectedSkyline``, ``SkylineDetectConfig``,
  ``sea_horizon_attitude``, ``evaluate_ir_horizon``;
- the estimate (3.2.3-3.2.4, :mod:`.estimator`): ``estimate_attitude``,
  ``estimate_sequence``, ``AttitudeEstimator``, ``EstimateConfig``, ``AttitudeGuess``,
  ``AttitudeEstimate``, ``synthetic_skyline``, ``e_skyline``;
- calibration from a pan-tilt sweep (3.3.3, :mod:`.calibration`): ``calibrate_sweep``,
  ``CalibrationConfig``, ``CalibrationResult``, ``ptu_from_camera``.

Names are imported on first use, so ``import seacam.attitude`` (and the command line)
stays fast.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "DetectedSkyline": "skyline", "SkylineDetectConfig": "skyline", "detect_skyline": "skyline",
    "read_skyline_csv": "skyline", "evaluate_ir_horizon": "skyline",
    "sea_horizon_attitude": "estimator",
    "EstimateConfig": "estimator", "AttitudeGuess": "estimator", "AttitudeEstimate": "estimator",
    "AttitudeEstimator": "estimator", "estimate_attitude": "estimator", "estimate_sequence": "estimator",
    "synthetic_skyline": "estimator", "e_skyline": "estimator",
    "CalibrationConfig": "calibration", "CalibrationResult": "calibration", "calibrate_sweep": "calibration",
    "ptu_from_camera": "calibration",
    "demo_attitude": "demo",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'seacam.attitude' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"seacam.attitude.{module}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
