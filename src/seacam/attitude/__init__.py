"""Camera roll, pitch and yaw from the skyline and a Digital Surface Model (thesis ch. 3).

The pieces, in the order the estimate uses them:

- DSMs and skyline elements (3.2.1) live in :mod:`seacam.terrain` (shared with the
  simulator): ``read_dsm``, ``downsample``, ``generate_dsm``, ``skyline_elements``,
  ``SkylineConfig``, ``SkylineElements``, ``SkylineElementsCache``;
- the skyline in the image (3.2.2, :mod:`.horizon`): ``detect_skyline``,
  ``read_skyline_csv``, ``DetectedSkyline``, ``SkylineDetectConfig``,
  ``sea_horizon_attitude``, ``evaluate_ir_horizon``;
- the estimate (3.2.3-3.2.4, :mod:`.estimate`): ``estimate_attitude``,
  ``estimate_sequence``, ``AttitudeEstimator``, ``EstimateConfig``, ``AttitudeGuess``,
  ``AttitudeEstimate``, ``synthetic_skyline``, ``e_skyline``;
- calibration from a pan-tilt sweep (3.3.3, :mod:`.calibrate`): ``calibrate_sweep``,
  ``CalibrationConfig``, ``CalibrationResult``, ``ptu_from_camera``.

Names are imported on first use, so ``import seacam.attitude`` (and the command line)
stays fast.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "DetectedSkyline": "horizon", "SkylineDetectConfig": "horizon", "detect_skyline": "horizon",
    "read_skyline_csv": "horizon", "sea_horizon_attitude": "horizon_attitude",
    "evaluate_ir_horizon": "horizon_eval",
    "EstimateConfig": "estimate", "AttitudeGuess": "estimate", "AttitudeEstimate": "estimate",
    "AttitudeEstimator": "estimate", "estimate_attitude": "estimate", "estimate_sequence": "estimate",
    "synthetic_skyline": "estimate", "e_skyline": "estimate",
    "CalibrationConfig": "calibrate", "CalibrationResult": "calibrate", "calibrate_sweep": "calibrate",
    "ptu_from_camera": "calibrate",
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
