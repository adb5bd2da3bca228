"""Thermal search-and-rescue vision (thesis chapter 6): find objects on the sea in thermal
frames with an adaptive Gaussian mixture background model, put them on the map, cut chips,
classify them with the CNN of figure 6.10 and track them, alerting early for people.

Public surface: :mod:`~seacam.thermal.frames` (16-bit input, dataset-wide normalisation),
:mod:`~seacam.thermal.detect` (GMM detector), :mod:`~seacam.thermal.objects` (geometry
per object), :mod:`~seacam.thermal.chips` (chips and the dataset folder),
:mod:`~seacam.thermal.classifier` (network, training, cross-validation, calibration,
ONNX), :mod:`~seacam.thermal.pipeline` (the live pipeline).
"""

