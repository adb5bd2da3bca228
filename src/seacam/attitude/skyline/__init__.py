"""The skyline or sea horizon in a camera image (thesis 3.2.2): the thesis's threshold
detector, the learned sea-horizon detector, the choice between them, skylines read from a
CSV, and the evaluation on real infrared horizons."""

from seacam.attitude.skyline.csvfile import read_skyline_csv
from seacam.attitude.skyline.detect import detect_skyline
from seacam.attitude.skyline.ir_eval import evaluate_ir_horizon
from seacam.attitude.skyline.threshold import otsu_threshold, threshold_skyline
from seacam.attitude.skyline.types import METHODS, DetectedSkyline, SkylineDetectConfig, no_skyline

__all__ = ["DetectedSkyline", "SkylineDetectConfig", "METHODS", "detect_skyline", "threshold_skyline",
           "otsu_threshold", "read_skyline_csv", "evaluate_ir_horizon", "no_skyline"]
