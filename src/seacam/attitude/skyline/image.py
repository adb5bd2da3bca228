"""Image handling shared by the horizon detectors: grey conversion, integer downscaling
between working and full resolution, and sub-pixel refinement of an edge in a narrow band.

Pixel coordinates follow OpenCV: the centre of pixel (column c, row r) is at (c, r).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from seacam.errors import BadInputError

__all__ = ["to_grey", "band_grey", "grey_downscaled", "work_factor", "small_to_full",
           "parabolic_peak", "refine_rows_full", "skyline_sides"]


def _grey_float32(image: np.ndarray) -> np.ndarray:
    """(H, W[, 3|4]) BGR(A) or grey, uint8/uint16/float -> grey float32, uint on a 0-1 scale."""
    if image.ndim == 3:
        code = cv2.COLOR_BGR2GRAY if image.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
        if image.dtype not in (np.uint8, np.uint16, np.float32):
            image = image.astype(np.float32)
        image = cv2.cvtColor(np.ascontiguousarray(image), code)
    if image.dtype == np.uint8:
        return image.astype(np.float32) * np.float32(1 / 255)
    if image.dtype == np.uint16:
        return image.astype(np.float32) * np.float32(1 / 65535)
    return image.astype(np.float32)


def to_grey(image: np.ndarray, where: str | None = None) -> np.ndarray:
    """Grey float32 (H, W) on a 0-1 scale from (H, W), (H, W, 3) BGR or (H, W, 4) BGRA.

    uint8 is divided by 255, uint16 by 65535; floats are taken as they are.
    """
    image = np.asarray(image)
    if not (image.ndim == 2 or (image.ndim == 3 and image.shape[2] in (3, 4))):
        raise BadInputError("image", f"must be (H, W) or (H, W, 3|4), got shape {image.shape}", where)
    if image.shape[0] < 16 or image.shape[1] < 16:
        raise BadInputError("image", f"must be at least 16 x 16 pixels, got {image.shape}", where)
    if not (np.issubdtype(image.dtype, np.floating) or np.issubdtype(image.dtype, np.integer)):
        raise BadInputError("image", f"unsupported dtype {image.dtype}", where)
    grey = _grey_float32(image)
    if not np.isfinite(grey).all():
        raise BadInputError("image", "contains NaN or infinite values", where)
    return grey


def grey_downscaled(image: np.ndarray, factor: int, where: str | None = None) -> np.ndarray:
    """Grey 0-1 float32 copy (H // factor, W // factor) downscaled by an integer factor
    (area average; colour is averaged before the grey conversion, which is the same)."""
    image = np.asarray(image)
    if factor > 1:
        h, w = image.shape[0] // factor, image.shape[1] // factor
        cropped = np.ascontiguousarray(image[: h * factor, : w * factor])
        if cropped.dtype not in (np.uint8, np.uint16, np.float32):
            cropped = cropped.astype(np.float32)
        image = cv2.resize(cropped, (w, h), interpolation=cv2.INTER_AREA)
    return to_grey(image, where)


def work_factor(width: int, target_width: int) -> int:
    """Integer downscale factor bringing ``width`` to about ``target_width``."""
    return max(1, int(round(width / max(16, target_width))))


def small_to_full(coord_small: np.ndarray, factor: int) -> np.ndarray:
    """A pixel coordinate of the factor-downscaled copy in full-resolution pixels."""
    return (np.asarray(coord_small, dtype=np.float64) + 0.5) * factor - 0.5


def parabolic_peak(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    """Sub-pixel offset (-0.5..0.5) of the peak of ``values`` (N, K) at ``index`` (N,)."""
    k = values.shape[1]
    i = np.clip(index, 1, k - 2)
    n = np.arange(values.shape[0])
    a, b, c = values[n, i - 1], values[n, i], values[n, i + 1]
    den = a - 2.0 * b + c
    safe = np.where(np.abs(den) > 1e-12, den, -1.0)
    offset = np.where(np.abs(den) > 1e-12, 0.5 * (a - c) / safe, 0.0)
    return i + np.clip(offset, -0.5, 0.5)


def refine_rows_full(image: np.ndarray, rows_full: np.ndarray, half_px: int, sigma_px: float,
                     polarity: np.ndarray | float, smooth_columns_px: float = 1.0,
                     first_peak_fraction: float | None = None, half_level: bool = False):
    """Refine a coarse skyline in a narrow band at full resolution.

    Parameters
    ----------
    image : (H, W) or (H, W, C) array, full resolution.
    rows_full : (W,) coarse rows, full-resolution pixels.
    half_px : int, the band reaches +-half_px rows around the coarse rows.
    sigma_px : float, vertical Gaussian smoothing in the band.
    polarity : (W,) or scalar, +1 where intensity rises going down across the edge, -1 where
        it falls.
    smooth_columns_px : float, Gaussian smoothing along the band (across columns).
    first_peak_fraction : float, optional; take the first local peak from the top at least
        this fraction of the band's strongest instead of the strongest.
    half_level : bool; locate the edge where the profile crosses halfway between the two
        sides' levels, each extrapolated linearly to the edge from just beyond the blur,
        instead of at the gradient peak. A brightness ramp on one side only (a sky
        brightening to the horizon, hazy sea) shifts a gradient peak towards the ramp;
        the extrapolated half level follows the ramp and is not shifted.

    Returns
    -------
    rows : (W,) sub-pixel rows; strength : (W,) the signed step at the peak, grey levels
    per pixel (0-1 scale).
    """
    image = np.asarray(image)
    height, width = image.shape[:2]
    side = int(math.ceil(2.5 * math.hypot(sigma_px, 1.0)))  # beyond the blurred edge
    pad = int(math.ceil(3 * sigma_px)) + 1 + (side + _SIDE_SAMPLES if half_level else 0)
    offsets = np.arange(-half_px - pad, half_px + pad + 1)
    # the band follows the coarse rows sub-pixel (linear interpolation), so smoothing along
    # it mixes columns that are aligned with each other
    base = np.asarray(rows_full, dtype=np.float64)
    band_rows = np.clip(base[None, :] + offsets[:, None], 0.0, height - 1.0)
    low = np.minimum(np.floor(band_rows).astype(np.int64), height - 2)
    fraction = (band_rows - low).astype(np.float32)
    cols = np.arange(width)[None, :]
    upper, lower = band_grey(image[low, cols]), band_grey(image[low + 1, cols])
    band = upper + fraction * (lower - upper)
    band = cv2.GaussianBlur(np.ascontiguousarray(band), (0, 0), sigmaX=max(smooth_columns_px, 1e-3),
                            sigmaY=sigma_px, borderType=cv2.BORDER_REPLICATE)
    step = 0.5 * (band[2:] - band[:-2]) * np.asarray(polarity, dtype=np.float32)
    inner = step[pad - 1: pad - 1 + 2 * half_px + 1].T  # (W, 2h+1), offsets -h..h
    if first_peak_fraction is None:
        peak = np.argmax(inner, axis=1)
    else:
        # the thesis's "first step from the top": the first local peak at least this
        # fraction of the band's strongest (texture just below a skyline can be stronger)
        padded = np.pad(inner, ((0, 0), (1, 1)), mode="constant", constant_values=-np.inf)
        local = (inner >= padded[:, :-2]) & (inner >= padded[:, 2:])
        strong = inner >= first_peak_fraction * inner.max(axis=1, keepdims=True)
        candidates = local & strong
        peak = np.where(candidates.any(axis=1), np.argmax(candidates, axis=1), np.argmax(inner, axis=1))
    position = parabolic_peak(inner, peak)
    strength = inner[np.arange(width), np.clip(peak, 0, inner.shape[1] - 1)]
    if half_level:
        signed = band * np.asarray(polarity, dtype=np.float32)
        position = _half_level(signed, position + pad, side) - pad
    return base + position - half_px, strength


_SIDE_SAMPLES = 4


def _half_level(profile: np.ndarray, peak_rows: np.ndarray, side: int) -> np.ndarray:
    """Sub-pixel rows (W,) where each column of ``profile`` (R, W), rising across the edge
    near ``peak_rows`` (W,), crosses the midpoint of its two sides' levels extrapolated
    linearly to the edge from rows ``side`` .. ``side + 3`` away on each side."""
    n_rows, width = profile.shape
    cols = np.arange(width)
    centre = np.round(peak_rows).astype(np.int64)
    k = np.arange(_SIDE_SAMPLES)
    above_rows = np.clip(centre[:, None] - side - k[None, :], 0, n_rows - 1)   # (W, S)
    below_rows = np.clip(centre[:, None] + side + k[None, :], 0, n_rows - 1)
    above = profile[above_rows, cols[:, None]]
    below = profile[below_rows, cols[:, None]]

    def level_at(rows, values):
        x = rows - rows.mean(axis=1, keepdims=True)
        slope = (x * (values - values.mean(axis=1, keepdims=True))).sum(1) / np.maximum((x * x).sum(1), 1e-9)
        return values.mean(axis=1) + slope * (peak_rows - rows.mean(axis=1))

    middle = 0.5 * (level_at(above_rows, above) + level_at(below_rows, below))
    window = np.clip(centre[:, None] + np.arange(-side, side + 1)[None, :], 0, n_rows - 1)
    values = profile[window, cols[:, None]] - middle[:, None]               # rising through 0
    crossing = (values[:, :-1] < 0) & (values[:, 1:] >= 0)
    # the crossing nearest the gradient peak
    distance = np.abs(window[:, :-1] + 0.5 - peak_rows[:, None])
    distance = np.where(crossing, distance, np.inf)
    j = np.argmin(distance, axis=1)
    found = np.isfinite(distance[cols, j])
    v0, v1 = values[cols, j], values[cols, j + 1]
    row = window[cols, j] - v0 / np.where(v1 - v0 != 0, v1 - v0, 1.0)
    return np.where(found & (np.abs(row - peak_rows) <= side), row, peak_rows)


def band_grey(band: np.ndarray) -> np.ndarray:
    """A small (K, W[, C]) cut of an image as grey 0-1 float32 (K, W), unchecked."""
    return _grey_float32(band)


SIDES_WIDTH_PX = 384   # the copy the sides of a skyline are described on
SIDES_BAND_PX = (3, 25)  # rows of that copy above and below the line, nearest and farthest


def skyline_sides(small: np.ndarray, factor: int, columns: np.ndarray, rows: np.ndarray) -> tuple[float, float]:
    """What the two sides of a detected skyline say about it, for the estimator's verdict.

    On a copy of the grey working image ``small`` (downscaled from full resolution by
    ``factor``) brought to about :data:`SIDES_WIDTH_PX` wide, with the skyline's full-
    resolution ``columns``, ``rows`` (M,):

    - ``sky_roughness_ratio``: median |I - Gaussian(3 px)| in the rows 3-25 above the
      line over that in the rows 3-25 below it. Sky is smooth and terrain or sea textured,
      so it is well below 1 for a skyline with the sky above; above 1 the image is rougher
      on the sky side: the photo is upside down (or no sky is there);
    - ``contrast_spread``: the 10th percentile of the columns' contrast across the line
      (|mean of 2-3 rows above - mean of 2-3 rows below|, 1 px blur) over its 90th: near 1
      when the skyline is equally clear everywhere, low in haze, where the far ridges fade
      into the sky (contrast falls as exp(-extinction x distance)) and a detector may
      follow nearer ones.

    Either is NaN where it cannot be measured (a band of fewer than 50 pixels, no contrast).
    """
    more = work_factor(small.shape[1], SIDES_WIDTH_PX)
    copy = small if more == 1 else cv2.resize(
        small[: (small.shape[0] // more) * more, : (small.shape[1] // more) * more],
        (small.shape[1] // more, small.shape[0] // more), interpolation=cv2.INTER_AREA)
    copy = np.ascontiguousarray(copy, dtype=np.float32)
    scale = factor * more
    at = np.arange(copy.shape[1])
    line = (np.interp(small_to_full(at, scale), columns, rows) + 0.5) / scale - 0.5
    rough = np.abs(copy - cv2.GaussianBlur(copy, (0, 0), 3.0))
    r = np.arange(copy.shape[0])[:, None]
    near, far = SIDES_BAND_PX
    up = (r >= line - far) & (r <= line - near)
    down = (r >= line + near) & (r <= line + far)
    ratio = math.nan
    if up.sum() >= 50 and down.sum() >= 50:
        below = float(np.median(rough[down]))
        ratio = float(np.median(rough[up])) / below if below > 0 else math.nan
    blurred = cv2.GaussianBlur(copy, (0, 0), 1.0)

    def band(offsets):
        at_rows = np.clip(np.round(line[None, :] + np.asarray(offsets)[:, None]).astype(int), 0, copy.shape[0] - 1)
        return blurred[at_rows, at[None, :]].mean(axis=0)

    contrast = np.abs(band([-3, -2]) - band([2, 3]))
    strongest = float(np.percentile(contrast, 90))
    spread = float(np.percentile(contrast, 10)) / strongest if strongest > 0 else math.nan
    return ratio, spread
