"""The thesis's skyline detector (3.2.2): the first vertical intensity step per column,
made fast and sub-pixel on 16 MP images."""

from __future__ import annotations

import math

import cv2
import numpy as np

from seacam.attitude.skyline.image import grey_downscaled, refine_rows_full, small_to_full, work_factor
from seacam.attitude.skyline.types import DetectedSkyline, SkylineDetectConfig, no_skyline
from seacam.errors import BadInputError

__all__ = ["otsu_threshold", "threshold_skyline"]


# ------------------------------------------------------------------ thesis method 3.2.2
def otsu_threshold(values: np.ndarray, bins: int = 256) -> float:
    """Otsu's threshold of non-negative ``values`` (maximises the between-class variance)."""
    values = np.asarray(values, dtype=np.float64).ravel()
    top = float(values.max())
    if top <= 0:
        return math.inf
    hist, edges = np.histogram(values, bins=bins, range=(0.0, top))
    p = hist / hist.sum()
    centres = 0.5 * (edges[1:] + edges[:-1])
    w0 = np.cumsum(p)
    m0 = np.cumsum(p * centres)
    mean = m0[-1]
    w1 = 1.0 - w0
    with np.errstate(divide="ignore", invalid="ignore"):
        between = (mean * w0 - m0) ** 2 / (w0 * w1)
    between[~np.isfinite(between)] = -1.0
    return float(edges[int(np.argmax(between)) + 1])


def _running_median(values: np.ndarray, window: int) -> np.ndarray:
    """Running median of ``values`` over ``window`` (odd) samples, edges padded."""
    half = window // 2
    padded = np.pad(values, half, mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, window)
    return np.median(windows, axis=1)


def threshold_skyline(image: np.ndarray, config: SkylineDetectConfig = SkylineDetectConfig(),
                      where: str | None = None) -> DetectedSkyline:
    """The thesis's skyline detector (3.2.2), sub-pixel and fast at 16 MP.

    Grey, downscale by an integer factor to about ``work_width_px``, Gaussian blur, per
    column the first vertical step |I(r+1) - I(r)| from the top above the threshold
    (Otsu's on all column steps unless ``config.threshold``), moved down to that step's
    peak; columns far from the running median of their neighbours are outliers, removed
    with the columns that had no step and filled by linear interpolation (confidence 0).
    Each column is then refined in a band of a few pixels at full resolution.

    Parameters
    ----------
    image : (H, W) or (H, W, 3|4) uint8, uint16 or float array
    config : SkylineDetectConfig
    where : str, optional, the file name used in error messages

    Returns
    -------
    DetectedSkyline with one row per full-resolution column.

    Raises
    ------
    BadInputError
        "no skyline found" when too few columns have a step above the threshold.
    """
    image = np.asarray(image)
    if image.ndim not in (2, 3):
        raise BadInputError("image", f"must be (H, W) or (H, W, 3|4), got shape {image.shape}", where)
    height, width = image.shape[:2]
    factor = work_factor(width, config.work_width_px)
    small = grey_downscaled(image, factor, where)
    blurred = cv2.GaussianBlur(small, (0, 0), config.blur_sigma_px)
    signed = blurred[1:] - blurred[:-1]            # step between rows r and r + 1
    steps = np.abs(signed)
    margin = max(2, int(math.ceil(2 * config.blur_sigma_px)))  # blur border effects
    steps[:margin] = 0.0
    steps[-margin:] = 0.0
    if config.threshold is not None:
        threshold = config.threshold
    else:
        # steps across columns have the noise statistics of steps down them, and a
        # horizontal skyline hardly shows there
        noise = 1.4826 * float(np.median(np.abs(blurred[:, 1:] - blurred[:, :-1])))
        threshold = max(otsu_threshold(steps), config.noise_floor * noise)
    above = steps > threshold
    found = above.any(axis=0)
    first = np.argmax(above, axis=0)
    n_small = steps.shape[1]
    # walk down from the first crossing to the peak of that step (the blur spreads it)
    reach = int(math.ceil(3 * config.blur_sigma_px)) + 1
    window_rows = np.clip(first[None, :] + np.arange(reach)[:, None], 0, steps.shape[0] - 1)
    window = steps[window_rows, np.arange(n_small)[None, :]]
    rising = np.cumprod(np.diff(window, axis=0, prepend=window[:1]) >= 0, axis=0)
    peak = first + np.maximum(rising.sum(axis=0) - 1, 0)
    peak_value = steps[peak, np.arange(n_small)]
    rows_small = peak + 0.5

    valid = found.copy()
    if valid.sum() >= 3:
        window_len = 2 * max(5, n_small // 100) + 1
        filled = np.interp(np.arange(n_small), np.flatnonzero(valid), rows_small[valid])
        median = _running_median(filled, window_len)
        valid &= np.abs(rows_small - median) <= config.outlier_px
    if valid.sum() < max(2, config.min_valid_fraction * n_small):
        raise no_skyline(where)
    good = np.flatnonzero(valid)
    rows_small = np.interp(np.arange(n_small), good, rows_small[good])
    polarity_small = np.sign(signed[np.clip(np.round(rows_small - 0.5).astype(int), 0,
                                            signed.shape[0] - 1), np.arange(n_small)])
    polarity_small[polarity_small == 0] = 1.0

    columns = np.arange(width, dtype=np.float64)
    col_small = small_to_full(np.arange(n_small), factor)
    coarse = np.interp(columns, col_small, small_to_full(rows_small, factor))
    polarity = np.interp(columns, col_small, polarity_small)
    polarity = np.where(polarity >= 0, 1.0, -1.0)
    if factor > 1:
        rows, strength = refine_rows_full(image, coarse, half_px=factor + 2,
                                          sigma_px=config.refine_sigma_px, polarity=polarity,
                                          first_peak_fraction=0.5)
        # a refinement that lands on the band's edge found another edge: keep the coarse row
        rows = np.where(np.abs(rows - coarse) < factor + 1.5, rows, coarse)
    else:
        rows, strength = refine_rows_full(image, coarse, half_px=2, sigma_px=config.refine_sigma_px,
                                          polarity=polarity, first_peak_fraction=0.5)
        rows = np.where(np.abs(rows - coarse) < 2.0, rows, coarse)
    conf_small = np.where(valid, np.clip(peak_value / (2.0 * threshold), 0.0, 1.0), 0.0)
    nearest = np.clip(np.round((columns + 0.5) / factor - 0.5).astype(int), 0, n_small - 1)
    confidence = conf_small[nearest]
    rows = np.clip(rows, 0.0, height - 1.0)
    return DetectedSkyline(columns, rows, confidence, "threshold", float(valid.mean()))

