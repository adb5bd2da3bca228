"""Thermal search-and-rescue vision (thesis chapter 6): find objects on the sea in thermal
frames with an adaptive Gaussian mixture background model, put them on the map, cut chips,
classify them with the CNN of figure 6.10 and track them, alerting early for people.

Public surface: :mod:`~seacam.thermal.frames` (16-bit input, dataset-wide normalisation),
:mod:`~seacam.thermal.detect` (GMM detector), :mod:`~seacam.thermal.objects` (geometry
per object), :mod:`~seacam.thermal.chips` (chips and the dataset folder),
:mod:`~seacam.thermal.classifier` (network, training, cross-validation, calibration,
ONNX), :mod:`~seacam.thermal.pipeline` (the live pipeline).
"""

from seacam.thermal.chips import (ChipConfig, Dataset, LabelRule, auto_label, chip_side_px, cut_chip, read_dataset,
                                  write_dataset)
from seacam.thermal.importer import hituav_pose_rows, import_coco
from seacam.thermal.detect import Blob, Detector, DetectorConfig
from seacam.thermal.frames import Normalisation, load_thermal, normalisation_of, to_8bit
from seacam.thermal.objects import ObjectGeometry, object_geometry

__all__ = ["Blob", "Detector", "DetectorConfig", "Normalisation", "load_thermal", "normalisation_of", "to_8bit",
           "ObjectGeometry", "object_geometry", "ChipConfig", "Dataset", "LabelRule", "auto_label",
           "chip_side_px", "cut_chip", "import_coco", "hituav_pose_rows", "read_dataset", "write_dataset"]
