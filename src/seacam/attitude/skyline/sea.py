"""The sea horizon in an image: candidate lines ranked by a small learned model.

Why not the thesis's detector: on real thermal sea images the sky brightens smoothly down
to a weak horizon and the strongest edges are surf lines below it, so a
first-step-above-threshold or strongest-edge detector lands 15-40 px off. What marks the
horizon there is the *end of the sky's smooth ramp*: the row-mean profile along the
horizon's direction rises, and at the horizon its slope drops (a "kink"), with the
rougher sea below. Averaging along a candidate line's direction over the whole width lifts
that weak kink out of the noise.

Steps, on a copy downscaled to about 384 px wide (:data:`SEA_WORK_WIDTH_PX`):

1. If the top of the image is brighter than the bottom (a daylight sky over a darker
   sea) the image is inverted, so the sky is the darker side as in thermal images.
2. For every slope within +-``max_roll_deg`` (0.25 deg steps) the row means along lines
   of that slope, their gradient g and the kink K(y) = mean g over [y-2, y) - mean g over
   [y, y+2), in units of its median absolute deviation; the strongest 2-D local maxima of
   K over (slope, row) are the candidate lines.
3. Each candidate is refined (gradient peaks of 12 column bands, robust weighted line
   fit), then described by 14 features (:func:`candidate_features`) and scored by a
   logistic model (:mod:`seacam.attitude.skyline.ranker`); the best one wins and its
   probability is the result's ``quality``.
4. The winning line is refined per column at full resolution in a band of a few pixels:
   the edge is where the profile crosses halfway between the sky's and the sea's levels,
   each extrapolated linearly to the edge (:data:`HALF_LEVEL`; a gradient peak would be
   pulled towards a brightness ramp on one side: the sky brightening down to the horizon,
   a hazy sea brightening up to it), and a robust quadratic (lens distortion bends the
   line slightly) is fitted through the columns' edges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numba import njit
from scipy.ndimage import maximum_filter

from seacam.attitude.skyline.types import DetectedSkyline, SkylineDetectConfig, no_skyline
from seacam.attitude.skyline.image import (
    grey_downscaled,
    parabolic_peak,
    refine_rows_full,
    skyline_sides,
    small_to_full,
    work_factor,
)
from seacam.errors import BadInputError

__all__ = ["SEA_WORK_WIDTH_PX", "SeaCandidates", "sea_candidates", "candidate_features",
           "sea_horizon", "N_FEATURES"]

SEA_WORK_WIDTH_PX = 384
SLOPE_STEP_DEG = 0.25
MAX_CANDIDATES = 120
KINK_HALF_PX = 2
N_BANDS = 12
STRIP_ABOVE_PX = 32   # the features look at most 30 rows above the line
STRIP_BELOW_PX = 24   # and 20 below
N_FEATURES = 14
HALF_LEVEL = True  # real IR: bias -0.82 -> -0.30 px, mean error 1.55 -> 1.33 px (held out)


def _box(values: np.ndarray, start: int, stop: int) -> np.ndarray:
    """Mean of ``values`` (..., H) over rows [y + start, y + stop) for every y; NaN where
    that window leaves the array."""
    height = values.shape[-1]
    cumulative = np.concatenate([np.zeros(values.shape[:-1] + (1,)), np.cumsum(values, -1)], -1)
    y = np.arange(height)
    lo, hi = np.clip(y + start, 0, height), np.clip(y + stop, 0, height)
    out = (cumulative[..., hi] - cumulative[..., lo]) / (stop - start)
    out[..., (y + start < 0) | (y + stop > height)] = np.nan
    return out


@njit(cache=True, fastmath=True)
def _sample_kernel(image, slopes, offsets, rows, out):
    height, width = image.shape
    xc = (width - 1) / 2.0
    for k in range(slopes.size):
        for j in range(rows.size):
            base = offsets[k] + rows[j]
            for x in range(width):
                y = base + slopes[k] * (x - xc)
                if y <= 0.0:
                    out[k, j, x] = image[0, x]
                elif y >= height - 1:
                    out[k, j, x] = image[height - 1, x]
                else:
                    i = int(y)
                    f = y - i
                    out[k, j, x] = (1.0 - f) * image[i, x] + f * image[i + 1, x]


@njit(cache=True, fastmath=True)
def _strip_stats_kernel(image, rough, slopes, offsets, rows, mean, spread, dx, rough_mean):
    height, width = image.shape
    xc = (width - 1) / 2.0
    for k in range(slopes.size):
        for j in range(rows.size):
            base = offsets[k] + rows[j]
            s1 = 0.0
            s2 = 0.0
            sd = 0.0
            sr = 0.0
            previous = 0.0
            for x in range(width):
                y = base + slopes[k] * (x - xc)
                if y <= 0.0:
                    i = 0
                    f = 0.0
                elif y >= height - 1:
                    i = height - 2
                    f = 1.0
                else:
                    i = int(y)
                    f = y - i
                v = (1.0 - f) * image[i, x] + f * image[i + 1, x]
                s1 += v
                s2 += v * v
                sr += (1.0 - f) * rough[i, x] + f * rough[i + 1, x]
                if x > 0:
                    sd += abs(v - previous)
                previous = v
            m = s1 / width
            mean[k, j] = m
            spread[k, j] = np.sqrt(max(s2 / width - m * m, 0.0))
            dx[k, j] = sd / (width - 1)
            rough_mean[k, j] = sr / width


@njit(cache=True, fastmath=True)
def _profiles_kernel(blocks, shifts, out):
    n_slopes, n_blocks = shifts.shape
    height = blocks.shape[1]
    for s in range(n_slopes):
        for b in range(n_blocks):
            d = shifts[s, b]
            for y in range(height):
                p = y + d
                if p <= 0.0:
                    v = blocks[b, 0]
                elif p >= height - 1:
                    v = blocks[b, height - 1]
                else:
                    i = int(p)
                    f = p - i
                    v = (1.0 - f) * blocks[b, i] + f * blocks[b, i + 1]
                out[s, y] += v
    out /= n_blocks


def _sample(image: np.ndarray, slopes, offsets, rows) -> np.ndarray:
    """Straightened strips (N, R, W) of ``image`` along the lines
    row(x) = offset + r + slope (x - (W-1)/2), linear interpolation, edges clamped."""
    slopes = np.ascontiguousarray(slopes, dtype=np.float64)
    offsets = np.ascontiguousarray(offsets, dtype=np.float64)
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    out = np.empty((slopes.size, rows.size, image.shape[1]), np.float32)
    _sample_kernel(np.ascontiguousarray(image, dtype=np.float32), slopes, offsets, rows, out)
    return out


def slanted_profiles(image: np.ndarray, slopes: np.ndarray, block_px: int = 2) -> np.ndarray:
    """Row means (S, H) of ``image`` along lines of each slope through row y at the centre
    column, from means of ``block_px``-wide column blocks each shifted as a whole (at a
    slope of 0.27, 15 deg, 2 px blocks smear a line by +-0.25 px)."""
    height, width = image.shape
    n_blocks = width // block_px
    blocks = image[:, : n_blocks * block_px].reshape(height, n_blocks, block_px).mean(2).T
    centres = np.arange(n_blocks) * block_px + (block_px - 1) / 2 - (width - 1) / 2
    shifts = np.asarray(slopes, dtype=np.float64)[:, None] * centres[None, :]
    out = np.zeros((shifts.shape[0], height), np.float64)
    _profiles_kernel(np.ascontiguousarray(blocks, dtype=np.float64), shifts, out)
    return out


@dataclass(frozen=True)
class SeaCandidates:
    """Candidate horizon lines of one working image and what is needed to describe them.

    Attributes
    ----------
    image : (h, w) float32, blurred working image (inverted if the sky was brighter)
    roughness : (h, w) float32, |image - Gaussian(3 px)|, the local texture
    slopes_grid : (S,) slopes searched (rows per column)
    kink_z : (S, h) the kink K in MAD units for each slope and row
    slopes, offsets, z : (N,) candidate lines row(x) = offset + slope (x - (w-1)/2) after
        refinement, and their kink strength
    moved_px : (N,) how far the refinement moved each line (mean over the image ends)
    inverted : bool
    significance : (N,) each candidate's kink over the kink that pixel noise alone gives
    """

    image: np.ndarray
    roughness: np.ndarray
    slopes_grid: np.ndarray
    kink_z: np.ndarray
    slopes: np.ndarray
    offsets: np.ndarray
    z: np.ndarray
    moved_px: np.ndarray
    inverted: bool
    significance: np.ndarray


def refine_lines(image: np.ndarray, slopes: np.ndarray, offsets: np.ndarray,
                 half_px: int = 5, iterations: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Refine lines to the gradient peaks of :data:`N_BANDS` column bands (robust LS).

    Returns refined (slopes, offsets), each (N,).
    """
    height, width = image.shape
    band_width = width // N_BANDS
    xc = (np.arange(N_BANDS) * band_width + (band_width - 1) / 2) - (width - 1) / 2
    rows = np.arange(-half_px - 1, half_px + 2, dtype=np.float64)
    slopes, offsets = slopes.astype(np.float64).copy(), offsets.astype(np.float64).copy()
    n = slopes.size
    for _ in range(iterations):
        strips = _sample(image, slopes, offsets, rows)[:, :, : N_BANDS * band_width]
        profiles = strips.reshape(n, rows.size, N_BANDS, band_width).mean(-1)   # (N, R, B)
        gradient = 0.5 * (profiles[:, 2:] - profiles[:, :-2])                  # (N, 2h+1, B)
        g = np.moveaxis(gradient, 1, 2).reshape(n * N_BANDS, -1)
        peak = np.argmax(g, axis=1)
        dy = (parabolic_peak(g, peak) - half_px).reshape(n, N_BANDS)
        weight = np.maximum(g[np.arange(g.shape[0]), peak], 0.0).reshape(n, N_BANDS) + 1e-9
        keep = np.ones_like(dy, dtype=bool)
        for _ in range(3):
            w = weight * keep
            sw, sx, sy = w.sum(1), (w * xc).sum(1), (w * dy).sum(1)
            sxx, sxy = (w * xc * xc).sum(1), (w * xc * dy).sum(1)
            det = sw * sxx - sx * sx
            ok = det > 1e-9
            b = np.where(ok, (sw * sxy - sx * sy) / np.where(ok, det, 1.0), 0.0)
            a = np.where(sw > 0, (sy - b * sx) / np.where(sw > 0, sw, 1.0), 0.0)
            residual = dy - (a[:, None] + b[:, None] * xc[None, :])
            masked = np.where(keep, np.abs(residual), np.nan)
            with np.errstate(all="ignore"):
                sigma = 1.4826 * np.nanmedian(masked, axis=1) + 0.3
            keep = np.abs(residual) <= 3.0 * sigma[:, None]
        offsets += a
        slopes += b
    return slopes, offsets


def sea_candidates(grey_small: np.ndarray, max_roll_deg: float = 15.0,
                   max_candidates: int = MAX_CANDIDATES) -> SeaCandidates:
    """Candidate horizon lines of a grey working image (h, w), steps 1-3 of the module."""
    height, width = grey_small.shape
    quarter = max(1, height // 4)
    inverted = float(grey_small[:quarter].mean()) > float(grey_small[-quarter:].mean())
    image = -grey_small if inverted else grey_small
    image = cv2.GaussianBlur(np.ascontiguousarray(image, dtype=np.float32), (0, 0), 1.0)
    roughness = np.abs(image - cv2.GaussianBlur(image, (0, 0), 3.0))
    degrees = np.arange(-max_roll_deg, max_roll_deg + 1e-9, SLOPE_STEP_DEG)
    slopes_grid = np.tan(np.radians(degrees))
    profiles = slanted_profiles(image, slopes_grid)                                  # (S, h)
    gradient = np.gradient(profiles, axis=1)
    kink = np.nan_to_num(_box(gradient, -KINK_HALF_PX, 0) - _box(gradient, 0, KINK_HALF_PX))
    mad = np.median(np.abs(kink - np.median(kink, axis=1, keepdims=True)), axis=1) + 1e-9
    kink_z = kink / mad[:, None]
    margin = max(8, height // 30)
    peaks = (kink_z == maximum_filter(kink_z, size=(5, 5))) & (kink_z > 3.0)
    peaks[:, :margin] = False
    peaks[:, -margin:] = False
    si, yi = np.nonzero(peaks)
    if si.size == 0:
        raise BadInputError("image", "no skyline found")
    order = np.argsort(-kink_z[si, yi], kind="stable")[:max_candidates]
    si, yi = si[order], yi[order]
    significance = kink[si, yi] / _kink_noise(grey_small)
    slopes0, offsets0 = slopes_grid[si], yi.astype(np.float64)
    slopes, offsets = refine_lines(image, slopes0, offsets0)
    half_width = (width - 1) / 2
    moved = 0.5 * (np.abs(offsets - offsets0 + (slopes - slopes0) * half_width)
                   + np.abs(offsets - offsets0 - (slopes - slopes0) * half_width))
    # a refinement that wandered off found some other edge: keep the grid line
    wandered = (moved > 6.0) | ~np.isfinite(moved)
    slopes = np.where(wandered, slopes0, slopes)
    offsets = np.where(wandered, offsets0, offsets)
    return SeaCandidates(image, roughness, slopes_grid, kink_z, slopes, offsets,
                         kink_z[si, yi], np.where(wandered, 0.0, moved), inverted, significance)


def _kink_noise(grey_small: np.ndarray) -> float:
    """Standard deviation of the kink K that pixel noise alone gives a full-width profile.

    Half the difference of neighbouring columns keeps the noise (per profile row the same
    variance as the mean over all columns) and cancels anything smooth along the rows; its
    profile goes through the same blur and kink operator as the image's.
    """
    even = (grey_small.shape[1] // 2) * 2
    difference = 0.5 * (grey_small[:, 0:even:2].astype(np.float64) - grey_small[:, 1:even:2])
    profile = np.convolve(difference.mean(1), _gaussian_kernel(1.0), mode="same")
    gradient = np.gradient(profile)
    kink = np.nan_to_num(_box(gradient[None, :], -KINK_HALF_PX, 0) - _box(gradient[None, :], 0, KINK_HALF_PX))[0]
    inner = kink[4 * KINK_HALF_PX: -4 * KINK_HALF_PX]
    return float(1.4826 * np.median(np.abs(inner - np.median(inner)))) + 1e-12


def _gaussian_kernel(sigma: float) -> np.ndarray:
    radius = int(math.ceil(4 * sigma))
    x = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (x / sigma) ** 2)
    return kernel / kernel.sum()


def candidate_features(c: SeaCandidates) -> np.ndarray:
    """(N, :data:`N_FEATURES`) description of each candidate line, for the ranker.

    0 log kink strength; 1 gradient at the line; 2, 3 log roughness and |d/dx| below over
    above; 4 mean step across the line; 5 strongest kink above, relative; 6 row / height;
    7 strong candidates above; 8 refinement shift; 9 brightness above vs the image;
    10, 11 log row spread above and below over the typical roughness; 12 |slope|;
    13 the sky ramp just above. Intensities in units of the image's standard deviation.
    """
    image, height = c.image, c.image.shape[0]
    rows = np.arange(-STRIP_ABOVE_PX, STRIP_BELOW_PX + 1, dtype=np.float64)
    shape = (c.slopes.size, rows.size)
    mean, spread, dx_rows, rough_rows = (np.empty(shape) for _ in range(4))
    _strip_stats_kernel(np.ascontiguousarray(image, dtype=np.float32),
                        np.ascontiguousarray(c.roughness, dtype=np.float32),
                        np.ascontiguousarray(c.slopes, dtype=np.float64),
                        np.ascontiguousarray(c.offsets, dtype=np.float64), rows,
                        mean, spread, dx_rows, rough_rows)
    gradient = np.gradient(mean, axis=1)
    centre = STRIP_ABOVE_PX

    def seg(values, start, stop):
        return values[:, centre + start: centre + stop].mean(1)

    std = float(image.std()) + 1e-9
    typical = float(np.median(c.roughness)) + 1e-9
    slope_index = np.argmin(np.abs(c.slopes_grid[None, :] - c.slopes[:, None]), axis=1)
    kink_above = np.zeros(c.slopes.size)
    for k in range(c.slopes.size):
        stop = int(round(c.offsets[k])) - 4
        if stop > 1:
            kink_above[k] = max(float(c.kink_z[slope_index[k], :stop].max()), 0.0)
    half_width = (image.shape[1] - 1) / 2
    near = (np.abs(c.slopes[:, None] - c.slopes[None, :]) * half_width < 10)
    higher = c.offsets[None, :] < c.offsets[:, None] - 4
    stronger = c.z[None, :] > 0.5 * c.z[:, None]
    above = (near & higher & stronger).sum(1)
    eps = 1e-3 / 255
    features = np.column_stack([
        np.log(np.maximum(c.z, 1e-9)),
        gradient[:, centre] * height / std / 100.0,
        np.log((seg(rough_rows, 1, 15) + eps) / (seg(rough_rows, -15, -1) + eps)),
        np.log((seg(dx_rows, 1, 15) + eps) / (seg(dx_rows, -15, -1) + eps)),
        (seg(mean, 1, 10) - seg(mean, -10, -1)) / std,
        np.log1p(kink_above / np.maximum(c.z, 1e-9)),
        c.offsets / height,
        above.astype(np.float64),
        c.moved_px,
        (seg(mean, -10, -1) - float(image.mean())) / std,
        np.log((seg(spread, -20, -2) + eps) / typical),
        np.log((seg(spread, 2, 20) + eps) / typical),
        np.abs(c.slopes) * 10.0,
        (seg(mean, -30, -15) - seg(mean, -15, -1)) / std,
    ])
    return np.nan_to_num(features, nan=0.0, posinf=0.0, neginf=0.0)


def sea_horizon(image: np.ndarray, config: SkylineDetectConfig = SkylineDetectConfig(),
                where: str | None = None, model=None, band=None) -> DetectedSkyline:
    """The sea horizon of one image (module steps 1-4), one sub-pixel row per column.

    Parameters
    ----------
    image : (H, W) or (H, W, 3|4) uint8, uint16 or float array
    config : SkylineDetectConfig (``max_roll_deg``, ``refine_sigma_px`` are used)
    where : str, optional, the file name in error messages
    model : HorizonRanker, optional (default: the shipped one)
    band : ((W,), (W,)) float arrays, optional
        The rows between which the horizon can lie in each column, full-resolution pixels
        (a prior from the camera's altitude, i.e. the dip, and its attitude limits:
        :func:`seacam.attitude.estimator.sea_horizon.horizon_band_rows`). Candidate lines
        leaving it at the image's first, middle or last column are not considered (a
        straight cloud edge or surf line elsewhere cannot win); NaN or infinite bounds do
        not constrain.

    Returns
    -------
    DetectedSkyline, method "sea", quality = the ranker's probability of the chosen line.
    """
    from seacam.attitude.skyline.ranker import default_ranker

    ranker = model if model is not None else default_ranker()
    image = np.asarray(image)
    if image.ndim not in (2, 3):
        raise BadInputError("image", f"must be (H, W) or (H, W, 3|4), got shape {image.shape}", where)
    height, width = image.shape[:2]
    factor = work_factor(width, SEA_WORK_WIDTH_PX)
    small = grey_downscaled(image, factor, where)
    try:
        c = sea_candidates(small, config.max_roll_deg)
    except BadInputError:
        raise no_skyline(where) from None
    features = candidate_features(c)
    probability = ranker.probability(features)
    significant = c.significance >= config.sea_min_significance
    if not significant.any():
        raise no_skyline(where)
    if band is not None:
        significant &= _inside_band(c, band, factor, small.shape[1], width)
        if not significant.any():
            raise no_skyline(where)
    # the sky above a sea horizon is smoother than the sea below it; a cloud's edge has the
    # (textured) cloud above and smooth sky below: such lines go while a line of the
    # horizon's kind is left (feature 2: log roughness below over above)
    smooth_above = features[:, 2] > 0.0
    if (significant & smooth_above).any():
        significant &= smooth_above
    best = int(np.argmax(np.where(significant, probability, -1.0)))
    quality = float(probability[best])
    slope, offset = float(c.slopes[best]), float(c.offsets[best])
    columns = np.arange(width, dtype=np.float64)
    x_small = (columns + 0.5) / factor - 0.5
    w_small = small.shape[1]
    line_small = offset + slope * (x_small - (w_small - 1) / 2)
    line = small_to_full(line_small, factor)
    polarity = -1.0 if c.inverted else 1.0
    half = factor + 2
    rows, strength = refine_rows_full(image, line, half_px=half, sigma_px=config.refine_sigma_px,
                                      polarity=polarity, smooth_columns_px=4.0 * factor,
                                      half_level=HALF_LEVEL)
    # equal weights: a wave crest right below the horizon is a strong edge too
    fitted, inlier = _robust_quadratic(columns, rows, (strength > 0).astype(np.float64), width)
    if not np.all(np.isfinite(fitted)) or np.max(np.abs(fitted - line)) > half + 1:
        fitted, inlier = line, np.ones(width, bool)
    scale = float(np.median(strength[inlier])) if inlier.any() else 0.0
    local = np.clip(strength / scale, 0.0, 1.0) if scale > 0 else np.ones(width)
    confidence = np.where(inlier, quality * local, 0.0)
    inside = (fitted >= 0) & (fitted <= height - 1)
    if inside.sum() < 2:
        raise no_skyline(where)
    sides = skyline_sides(small, factor, columns[inside], fitted[inside])
    return DetectedSkyline(columns[inside], fitted[inside], confidence[inside], "sea", quality,
                           sky_roughness_ratio=sides[0], contrast_spread=sides[1])


def _inside_band(c: SeaCandidates, band, factor: int, small_width: int, width: int) -> np.ndarray:
    """(N,) bool: candidate lines within ``band`` (low, high rows per full column) at the
    image's first, middle and last columns."""
    low, high = (np.asarray(b, dtype=np.float64).ravel() for b in band)
    if low.shape != (width,) or high.shape != (width,):
        raise BadInputError("band", f"needs ({width},) low and high rows, got {low.shape} and {high.shape}")
    columns = np.array([0, (width - 1) // 2, width - 1])
    x_small = (columns + 0.5) / factor - 0.5
    rows = small_to_full(c.offsets[:, None] + c.slopes[:, None] * (x_small[None, :] - (small_width - 1) / 2),
                         factor)
    lo = np.where(np.isfinite(low[columns]), low[columns], -np.inf)
    hi = np.where(np.isfinite(high[columns]), high[columns], np.inf)
    return np.all((rows >= lo[None, :]) & (rows <= hi[None, :]), axis=1)


def _robust_quadratic(columns, rows, weight, width, iterations: int = 4):
    """Weighted robust (Tukey) quadratic rows(columns); returns (fitted rows, inliers)."""
    u = (columns - (width - 1) / 2) / max(1.0, (width - 1) / 2)
    design = np.column_stack([np.ones_like(u), u, u * u])
    w = weight + 1e-12
    fitted = rows
    inlier = np.ones(columns.size, bool)
    for _ in range(iterations):
        sqrt_w = np.sqrt(w)[:, None]
        coef, *_ = np.linalg.lstsq(design * sqrt_w, rows * sqrt_w[:, 0], rcond=None)
        fitted = design @ coef
        residual = rows - fitted
        sigma = 1.4826 * float(np.median(np.abs(residual[inlier]))) + 0.05
        r = residual / (4.685 * sigma)
        inlier = np.abs(r) < 1.0
        w = weight * np.where(inlier, (1 - r * r) ** 2, 0.0) + 1e-12
    return fitted, inlier
