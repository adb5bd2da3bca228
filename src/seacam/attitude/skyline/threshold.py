"""The thesis's skyline detector (3.2.2): the first vertical intensity step per column,
made fast and sub-pixel on 16 MP images."""

from __future__ import annotations

import math

import cv2
import numpy as np

from seacam.attitude.skyline.image import (grey_downscaled, refine_rows_full, skyline_sides, small_to_full, to_grey,
                                          work_factor)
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
        threshold = max(otsu_threshold(steps), config.noise_floor * noise_of(blurred))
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

    strength = np.where(found, peak_value / threshold, 0.0)
    polarity_found = np.sign(signed[np.clip(peak, 0, signed.shape[0] - 1), np.arange(n_small)])
    above, levels = _above_frame(blurred, peak, strength, polarity_found, margin, noise_of(blurred), config)
    valid = found & ~above
    if valid.sum() >= 3:
        window_len = 2 * max(5, n_small // 100) + 1
        filled = np.interp(np.arange(n_small), np.flatnonzero(valid), rows_small[valid])
        median = _running_median(filled, window_len)
        valid &= np.abs(rows_small - median) <= config.outlier_px
    in_frame = int((~above).sum())
    if valid.sum() < max(2, config.min_valid_fraction * in_frame, 0.05 * n_small):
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
    above_full = np.zeros(width, dtype=bool)
    if above.any():
        # the working copy's top rows lie a few full rows down: decide at full resolution
        # near the marked columns (the top row itself terrain?) and read the rows of a
        # skyline just inside the frame there
        near = np.convolve(above.astype(float), np.ones(5), mode="same")[nearest] > 0
        depth = min(height, (margin + 4) * factor + 2)
        top_row, crossing = _top_rows_full(image, levels, depth, where)
        above_full = near & top_row
        inside = above[nearest] & ~top_row
        rows = np.where(inside & np.isfinite(crossing), crossing, rows)
        confidence = np.where(inside, 0.0, confidence)
        keep_inside = ~inside | np.isfinite(crossing)
    else:
        keep_inside = np.ones(width, dtype=bool)
    keep = ~above_full & keep_inside
    sides = skyline_sides(small, factor, columns[keep], rows[keep]) if keep.sum() >= 2 else (math.nan, math.nan)
    return DetectedSkyline(columns[keep], rows[keep], confidence[keep], "threshold",
                           float(valid.sum() / max(in_frame, 1)), columns[above_full], *sides)


def _top_rows_full(image: np.ndarray, levels: tuple[float, float], depth: int,
                   where: str | None) -> tuple[np.ndarray, np.ndarray]:
    """At full resolution, per column: is the skyline above the frame (the top row all
    terrain), and the sub-pixel row of a skyline within the top ``depth`` rows (NaN if
    there is none). ``levels``: (sky, terrain) brightness, 0-1 grey.

    A pixel row r covers rows r - 0.5 .. r + 0.5; its terrain share s is where the
    brightness lies between sky (0) and terrain (1). The skyline is at the 0.5 crossing
    of the shares down the column (linear between pixel centres), or in the top row
    itself. A top row with s >= 0.5 is "above the frame": the skyline is above its centre,
    within half a pixel of the edge or beyond (terrain's own texture makes s of a top row
    that is all terrain anything from ~0.5 up, so no finer split is possible there).
    """
    sky, terrain = levels
    strip = to_grey(image[:max(16, depth)], where)[:depth]
    # along the rows only: the vertical edge keeps its sharpness
    strip = cv2.blur(strip, (5, 1), borderType=cv2.BORDER_REFLECT)
    share = (strip - sky) / (terrain - sky)
    terrain_like = share >= 0.5
    above = terrain_like[0]
    first = np.argmax(terrain_like, axis=0)
    cols = np.arange(strip.shape[1])
    before = share[np.maximum(first - 1, 0), cols]
    after = share[first, cols]
    with np.errstate(divide="ignore", invalid="ignore"):
        crossing = first - 1 + (0.5 - before) / (after - before)
    found = terrain_like.any(axis=0) & ~above & np.isfinite(crossing)
    return above, np.where(found, crossing, np.nan)


def noise_of(blurred: np.ndarray) -> float:
    """Robust std of the steps between horizontally adjacent pixels: the noise a step
    down a column has too (a horizontal skyline hardly shows across columns)."""
    return 1.4826 * float(np.median(np.abs(blurred[:, 1:] - blurred[:, :-1])))


def _above_frame(blurred: np.ndarray, peak: np.ndarray, strength: np.ndarray, polarity: np.ndarray,
                 margin: int, noise: float, config: SkylineDetectConfig) -> tuple[np.ndarray, tuple]:
    """(W_small,) bool: columns of the working copy where the terrain rises above the frame,
    and the (sky, terrain) brightness levels that decided it.

    The top rows (below the blur border) fall into two brightness classes (Otsu) when the
    terrain rises above the top edge over part of the width: sky and terrain. The sky class
    is the one whose columns show the skyline: strong first steps (``strength``, in
    thresholds) whose sign goes from its brightness towards the other class's. A column
    of the other class is above the frame when its top rows are at least
    ``config.above_frame_share`` of the way from the sky's brightness to that of the
    terrain just below the skyline in the sky columns, unless the sky appears again lower
    down (3 rows in a row less than a quarter of the way: a cloud at the top, not terrain,
    which reaches down to the shore), and unless the skyline beside the run of marked
    columns stays more than 8 working rows below the top (terrain leaves the frame where
    its skyline reaches the top edge). Label runs shorter than a median window are
    smoothed away (a bright cloud's speck is not terrain).
    """
    n_rows, n_small = blurred.shape
    none = np.zeros(n_small, dtype=bool), (0.0, 1.0)
    top_rows = blurred[margin:margin + 3]
    if n_rows < margin + 12 or n_small < 16:
        return none
    top = top_rows.mean(axis=0)
    spread = float(np.ptp(top))
    if spread <= config.noise_floor * noise or spread <= 0:
        return none
    split = otsu_threshold(top - top.min()) + top.min()
    high = top > split
    window = 2 * max(2, n_small // 200) + 1
    high = _running_median(high.astype(np.float64), window) > 0.5
    if high.all() or not high.any():
        return none
    level = {True: float(np.median(top[high])), False: float(np.median(top[~high]))}
    if abs(level[True] - level[False]) <= config.noise_floor * noise:
        return none
    score = {}
    for cls in (True, False):
        towards_other = np.sign(level[not cls] - level[cls])
        members = high == cls
        score[cls] = float(np.mean(np.where(polarity[members] == towards_other,
                                            np.minimum(strength[members], 3.0), 0.0)))
    sky_cls = max(score, key=score.get)
    if score[sky_cls] - score[not sky_cls] < 0.5:
        return none  # no class shows the skyline clearly more: no terrain above the frame
    sky_columns = np.flatnonzero((high == sky_cls) & (strength > 1.0) & (peak < n_rows - 8))
    if sky_columns.size < 3:
        return none
    below = np.clip(peak[sky_columns, None] + np.arange(2, 6)[None, :], 0, n_rows - 1)
    terrain = float(np.median(blurred[below, sky_columns[:, None]]))
    sky = level[sky_cls]
    if abs(terrain - sky) <= config.noise_floor * noise:
        return none
    share = (top - sky) / (terrain - sky)
    above = (high != sky_cls) & (share >= config.above_frame_share)
    # terrain above the frame reaches down to the shore; a cloud at the top has sky again
    # below it: a column where 3 working rows in a row are sky-like (share < 0.25) is a
    # cloud's, not terrain's
    column_share = (blurred[margin:n_rows - margin] - sky) / (terrain - sky)
    skylike = (column_share < 0.25).astype(np.float64)
    runs = skylike[:-2] * skylike[1:-1] * skylike[2:]
    above &= ~(runs.max(axis=0) > 0)
    # and terrain leaves the frame where its skyline reaches the top: a run of marked
    # columns whose neighbours' skyline stays well below the top is a bright patch of sky
    found = strength > 1.0
    starts = np.flatnonzero(np.diff(np.concatenate([[0], above.astype(int)])) == 1)
    stops = np.flatnonzero(np.diff(np.concatenate([above.astype(int), [0]])) == -1) + 1
    for start, stop in zip(starts, stops):
        sides = np.concatenate([np.arange(max(0, start - 5), start), np.arange(stop, min(n_small, stop + 5))])
        sides = sides[found[sides]]
        if sides.size == 0 or peak[sides].min() > margin + 8:
            above[start:stop] = False
    return above, (sky, terrain)

