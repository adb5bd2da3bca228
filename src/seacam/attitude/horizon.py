"""The skyline or sea horizon in a camera image (thesis 3.2.2, and beyond it for the sea).

Three methods, chosen by :attr:`SkylineDetectConfig.method`:

``"threshold"``
    The thesis's method (3.2.2): grey, Gaussian blur, per column the first vertical
    intensity step from the top larger than a threshold (Otsu on the column steps unless
    given), outliers removed and filled by linear interpolation. Made fast on 16 MP by
    locating the step on a downscaled copy and refining it in a narrow band at full
    resolution, sub-pixel by a parabola through the gradient peak.
``"sea"``
    A straight-line sea horizon found by ranking candidate lines with a small learned
    model (:mod:`seacam.attitude.horizon_sea`), refined per column at full resolution.
``"auto"``
    Both, and the one that fits the geometry (a skyline never lies below the sea
    horizon; see :func:`detect_skyline`).

Pixel coordinates follow OpenCV: the centre of pixel (column c, row r) is at (c, r), so a
sharp step between rows r and r + 1 lies at row r + 0.5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from seacam.attitude.horizon_image import (
    grey_downscaled,
    refine_rows_full,
    small_to_full,
    work_factor,
)
from seacam.errors import BadInputError

__all__ = [
    "DetectedSkyline",
    "SkylineDetectConfig",
    "detect_skyline",
    "threshold_skyline",
    "read_skyline_csv",
    "no_skyline",
    "evaluate_ir_horizon",
    "METHODS",
]

METHODS = ("auto", "threshold", "sea")
AUTO_AGREE_PX = 3.0


@dataclass(frozen=True)
class DetectedSkyline:
    """A skyline or horizon found in (or read for) one image.

    Attributes
    ----------
    columns : (M,) float64
        Image columns, pixels (usually every column 0 .. width - 1).
    rows : (M,) float64
        Sub-pixel row of the skyline in each column, pixels (0 = centre of the top row).
    confidence : (M,) float64 in [0, 1]
        0 where a row was filled by interpolation, up to 1 for a clear edge.
    method : str
        ``"threshold"``, ``"sea"`` or ``"csv"``.
    quality : float in [0, 1]
        Whole-image trust: the sea ranker's probability, or the thesis method's fraction of
        columns with a clean edge.
    """

    columns: np.ndarray
    rows: np.ndarray
    confidence: np.ndarray
    method: str
    quality: float = 1.0

    def __len__(self) -> int:
        return int(self.columns.size)


@dataclass(frozen=True)
class SkylineDetectConfig:
    """Settings of :func:`detect_skyline`.

    Attributes
    ----------
    method : {"auto", "threshold", "sea"}
    threshold : float or None
        Manual step threshold of the thesis method: the step between vertically adjacent
        pixels of the blurred working copy (downscaled to about ``work_width_px``), on a 0-1
        intensity scale (None: Otsu on the column steps, with a noise floor).
    blur_sigma_px : float
        Gaussian blur of the downscaled working copy, working pixels.
    work_width_px : int
        The thesis method locates the step on a copy downscaled by an integer factor to
        about this width, then refines it at full resolution.
    refine_sigma_px : float
        Gaussian smoothing of the full-resolution refinement band, full-resolution pixels.
    outlier_px : float
        A column further than this from the running median of its neighbours is an
        outlier (working pixels), removed and filled by interpolation.
    min_valid_fraction : float
        Fewer columns with an edge than this fraction means "no skyline found".
    max_roll_deg : float
        The sea method searches horizon slopes within +-this angle.
    auto_sea_probability : float
        ``auto`` keeps the sea result when its ranker probability reaches this.
    noise_floor : float
        The automatic threshold is at least this many standard deviations of the steps that
        noise alone makes (estimated from neighbouring columns), so pure noise has no skyline.
    sea_min_significance : float
        A sea-horizon line's kink must exceed this many times the kink that pixel noise alone
        gives a full-width profile (real IR horizons: 32 and up; noise images: below 5).
    """

    method: str = "auto"
    threshold: float | None = None
    blur_sigma_px: float = 1.5
    work_width_px: int = 1152
    refine_sigma_px: float = 1.0
    outlier_px: float = 3.0
    min_valid_fraction: float = 0.25
    max_roll_deg: float = 15.0
    auto_sea_probability: float = 0.2
    noise_floor: float = 5.0
    sea_min_significance: float = 8.0

    def __post_init__(self):
        if self.method not in METHODS:
            raise BadInputError("method", f"must be one of {', '.join(METHODS)}, got {self.method!r}")
        if self.threshold is not None and not (math.isfinite(self.threshold) and self.threshold > 0):
            raise BadInputError("threshold", f"must be > 0, got {self.threshold!r}")
        for name in ("blur_sigma_px", "refine_sigma_px", "outlier_px"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise BadInputError(name, f"must be > 0, got {value!r}")
        if not 0 < self.max_roll_deg <= 45:
            raise BadInputError("max_roll_deg", f"must be in (0, 45], got {self.max_roll_deg!r}")


# ----------------------------------------------------------------------------- images
def no_skyline(where: str | None) -> BadInputError:
    """The error for an image without a skyline: "image: no skyline found in <file>"."""
    return BadInputError("image", f"no skyline found in {where or 'the image'}")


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


# ----------------------------------------------------------------------------- dispatch
def detect_skyline(image: np.ndarray, config: SkylineDetectConfig = SkylineDetectConfig(),
                   where: str | None = None, model=None) -> DetectedSkyline:
    """The skyline (terrain) or sea horizon in an image, one sub-pixel row per column.

    ``method="auto"`` runs both detectors and picks by geometry: a skyline is the upper
    envelope of the terrain and the sea horizon, so it never lies below the sea horizon.
    When the sea detector finds a line with ranker probability at least
    ``config.auto_sea_probability``:

    - if the thesis detector's skyline agrees with that line (within 3 px) in at least
      90 % of the columns, the image is a bare sea horizon and the line's robust fit is
      kept: "sea";
    - else, if the image between the two curves is rougher than the sky just above the
      line wherever the thesis skyline lies below the line (water: it went down to surf or
      waves), and not rougher wherever it lies above (sky: it went up to a cloud edge;
      terrain there would be rough) — "rougher" meaning a median |I - Gaussian 3 px| over
      1.5 times the sky's — "sea";
    - otherwise (terrain above the line, or the line running along terrain tops with sky
      below it) the thesis skyline: "threshold".

    Without such a line, the thesis skyline; if neither finds one, "no skyline found".

    Parameters
    ----------
    image : (H, W) or (H, W, 3|4) array, uint8, uint16 or float (0-1)
    config : SkylineDetectConfig
    where : str, optional, the file name used in error messages
    model : HorizonRanker, optional, the sea ranker (default: the shipped one)

    Raises
    ------
    BadInputError
        "no skyline found in <where>" when neither method finds one.
    """
    from seacam.attitude.horizon_sea import sea_horizon

    if config.method == "threshold":
        return threshold_skyline(image, config, where)
    if config.method == "sea":
        return sea_horizon(image, config, where, model)
    try:
        sea = sea_horizon(image, config, where, model)
    except BadInputError:
        sea = None
    try:
        thesis = threshold_skyline(image, config, where)
    except BadInputError:
        thesis = None
    if sea is None and thesis is None:
        raise no_skyline(where)
    if thesis is None:
        return sea
    if sea is None or sea.quality < config.auto_sea_probability:
        return thesis
    sea_rows = np.interp(thesis.columns, sea.columns, sea.rows)
    below = np.mean(thesis.rows > sea_rows + AUTO_AGREE_PX)
    above = np.mean(thesis.rows < sea_rows - AUTO_AGREE_PX)
    if 1.0 - below - above >= 0.9:
        return sea
    if below + above >= 0.05 and _sea_explains_thesis(image, sea_rows, thesis.rows):
        return sea
    return thesis


def _sea_explains_thesis(image: np.ndarray, sea_rows: np.ndarray, thesis_rows: np.ndarray) -> bool:
    """Where the thesis skyline leaves the sea line, is that explained by a sea horizon?

    Compares the roughness (median |I - Gaussian 3 px| on a ~384 px copy) of the image
    between the two curves with that of the sky just above the line: below the line it must
    be rougher (water: the thesis method went down to surf or waves), above the line it
    must not be (sky: it went up to a cloud edge; terrain would be rough), both by 1.5x.
    """
    height, width = image.shape[:2]
    factor = work_factor(width, 384)
    small = grey_downscaled(image, factor, None)
    rough = np.abs(small - cv2.GaussianBlur(small, (0, 0), 3.0))
    centres = small_to_full(np.arange(small.shape[1]), factor)
    line = (np.interp(centres, np.arange(width), sea_rows) + 0.5) / factor - 0.5
    other = (np.interp(centres, np.arange(width), thesis_rows) + 0.5) / factor - 0.5
    rows = np.arange(small.shape[0])[:, None]
    sky = (rows >= line - 12) & (rows <= line - 2) & (rows < other - 2)
    water = (rows >= line + 2) & (rows <= other - 2)
    aloft = (rows >= other + 2) & (rows <= line - 2)
    if sky.sum() < 50:
        return False
    reference = 1.5 * float(np.median(rough[sky]))
    if water.sum() >= 50 and not float(np.median(rough[water])) > reference:
        return False
    if aloft.sum() >= 50 and not float(np.median(rough[aloft])) <= reference:
        return False
    return bool(water.sum() >= 50 or aloft.sum() >= 50)


# --------------------------------------------------------------------------------- CSV
def read_skyline_csv(path: str | Path, image_size: tuple[int, int] | None = None) -> DetectedSkyline:
    """A skyline given as a CSV of (column, row[, confidence]) pixels; see
    :func:`seacam.attitude.horizon_csv.read_skyline_csv`."""
    from seacam.attitude.horizon_csv import read_skyline_csv as read

    return read(path, image_size)


def evaluate_ir_horizon(data_dir: str | Path, config: SkylineDetectConfig = SkylineDetectConfig(),
                        folds: int = 5) -> dict:
    """Score the sea method (cross-validated) and the thesis method on the real infrared
    horizons in ``data_dir``; see :func:`seacam.attitude.horizon_eval.evaluate_ir_horizon`."""
    from seacam.attitude.horizon_eval import evaluate_ir_horizon as evaluate

    return evaluate(data_dir, config, folds)
