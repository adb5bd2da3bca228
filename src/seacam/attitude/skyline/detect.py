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
    model (:mod:`seacam.attitude.skyline.sea`), refined per column at full resolution.
``"auto"``
    Both, and the one that fits the geometry (a skyline never lies below the sea
    horizon; see :func:`detect_skyline`).

Pixel coordinates follow OpenCV: the centre of pixel (column c, row r) is at (c, r), so a
sharp step between rows r and r + 1 lies at row r + 0.5.
"""


from __future__ import annotations

import cv2
import numpy as np

from seacam.attitude.skyline.image import grey_downscaled, small_to_full, work_factor
from seacam.attitude.skyline.sea import sea_horizon
from seacam.attitude.skyline.threshold import noise_of, threshold_skyline
from seacam.attitude.skyline.types import (AUTO_ABOVE_FRAME_SHARE, AUTO_AGREE_PX, AUTO_BELOW_SHARE, DetectedSkyline,
                                           SkylineDetectConfig, no_skyline)
from seacam.errors import BadInputError

__all__ = ["detect_skyline"]

RISE_WORK_ROWS = 6  # _horizon_seen_where_thesis_rises compares the rows 2-4 above the line
AUTO_STRONGER = 10.0  # a thesis skyline this many times the sea line's step: the line is the sky's


# ----------------------------------------------------------------------------- dispatch
def detect_skyline(image: np.ndarray, config: SkylineDetectConfig = SkylineDetectConfig(),
                   where: str | None = None, model=None, band=None) -> DetectedSkyline:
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

    Before those: where the thesis skyline lies more than 3 px below the sea line in at least
    ``AUTO_BELOW_SHARE`` of the columns and in more than it lies above, "sea" down to a
    ranker probability of ``config.auto_below_sea_probability`` (a
    skyline never lies below the sea horizon, and the thesis method takes the first strong
    step from the top, so a line above it that is an edge there, its contrast at least
    ``noise_floor`` times the noise, is the horizon's, the thesis method having gone down to
    surf or a shore; a line in a plain sky is no edge); and where the thesis method finds terrain above the frame (in more than
    ``AUTO_ABOVE_FRAME_SHARE`` of the columns), no sea horizon can be seen there, so a
    line the sea method found is on the terrain or the sky: "threshold".

    Without such a line, the thesis skyline; if neither finds one, "no skyline found".

    Parameters
    ----------
    image : (H, W) or (H, W, 3|4) array, uint8, uint16 or float (0-1)
    config : SkylineDetectConfig
    where : str, optional, the file name used in error messages
    model : HorizonRanker, optional, the sea ranker (default: the shipped one)
    band : ((W,), (W,)) float arrays, optional
        Where the sea horizon can lie in each column (from the altitude's dip and the
        camera's attitude limits, :func:`seacam.attitude.estimator.sea_horizon.horizon_band_rows`):
        the sea method looks for it only there (:func:`seacam.attitude.skyline.sea.sea_horizon`).

    Raises
    ------
    BadInputError
        "no skyline found in <where>" when neither method finds one.
    """
    if config.method == "threshold":
        return threshold_skyline(image, config, where)
    if config.method == "sea":
        return sea_horizon(image, config, where, model, band)
    try:
        sea = sea_horizon(image, config, where, model, band)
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
    if sea is None:
        return thesis
    if thesis.above_frame_fraction > AUTO_ABOVE_FRAME_SHARE:
        return thesis  # terrain above the frame: a sea horizon is hidden behind it
    sea_rows = np.interp(thesis.columns, sea.columns, sea.rows)
    below = np.mean(thesis.rows > sea_rows + AUTO_AGREE_PX)
    above = np.mean(thesis.rows < sea_rows - AUTO_AGREE_PX)
    # a line the ranker believes, or an edge along its whole width not far weaker than the
    # thesis skyline: a straight line cut through a terrain skyline has no edge where it
    # runs in the sky or the terrain (contrast spread <= 0.27 on rendered mountain photos)
    # and scores ~1e-4; one in a plain sky gradient above a skyline has a uniform but
    # faint contrast (the terrain's step 50 x its own), a real horizon under the surf
    # lines and cloud edges of the IR images 1-7 x
    believed = sea.quality >= config.auto_below_sea_probability
    if not believed and sea.contrast_spread >= config.auto_edge_spread:
        every = thesis.columns
        believed = _line_contrast(image, thesis, every) <= AUTO_STRONGER * _line_contrast(image, sea, every)
    if (below >= AUTO_BELOW_SHARE and below > above and believed
            and _line_contrast(image, sea, thesis.columns[thesis.rows > sea_rows + AUTO_AGREE_PX])
            >= config.noise_floor):
        # a skyline never lies below the sea horizon, and the thesis method takes the first
        # strong step from the top: a line above it is a real, weaker edge, the horizon's
        return sea
    # rising well above the line: beyond the rows just above it that tell sky from terrain
    rising = thesis.rows < sea_rows - (RISE_WORK_ROWS + 0.5) * work_factor(image.shape[1], 384)
    if np.mean(rising) >= AUTO_BELOW_SHARE and believed and _horizon_seen_where_thesis_rises(
            image, sea, thesis.columns[rising], thesis.columns[np.abs(thesis.rows - sea_rows) <= AUTO_AGREE_PX]):
        # terrain above the sea line would hide it: where the thesis skyline rose (to a
        # cloud edge) the line is still the same edge under the same sky
        return sea
    if sea.quality < config.auto_sea_probability:
        return thesis
    if 1.0 - below - above >= 0.9:
        return sea
    if below + above >= 0.05 and _sea_explains_thesis(image, sea, thesis):
        return sea
    return thesis


def _sea_explains_thesis(image: np.ndarray, sea: DetectedSkyline, thesis: DetectedSkyline) -> bool:
    """Where the thesis skyline leaves the sea line, is that explained by a sea horizon?

    Compares the roughness (median |I - Gaussian 3 px| on a ~384 px copy) of the image
    between the two curves with that of the sky just above the line: below the line it must
    be rougher (water: the thesis method went down to surf or waves), above the line it
    must not be (sky: it went up to a cloud edge; terrain would be rough), both by 1.5x.
    """
    height, width = image.shape[:2]
    every = np.arange(width, dtype=np.float64)
    sea_rows = np.interp(every, sea.columns, sea.rows)
    thesis_rows = np.interp(every, thesis.columns, thesis.rows)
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
        # the thesis skyline is far above the line everywhere: the sky (or cloud) above it
        sky = (rows >= other - 12) & (rows <= other - 2)
        if sky.sum() < 50:
            return False
    reference = 1.5 * float(np.median(rough[sky]))
    if water.sum() >= 50 and not float(np.median(rough[water])) > reference:
        return False
    if aloft.sum() >= 50 and not float(np.median(rough[aloft])) <= reference:
        return False
    return bool(water.sum() >= 50 or aloft.sum() >= 50)


def _horizon_seen_where_thesis_rises(image: np.ndarray, sea: DetectedSkyline, rising: np.ndarray,
                                     agreeing: np.ndarray) -> bool:
    """Is the sea line the same edge under the same sky where the thesis skyline rose above
    it (``rising`` columns, where it lies more than :data:`RISE_WORK_ROWS` rows of the
    ~384 px copy above the line) as where the two agree (``agreeing``, full-resolution
    columns)?

    Terrain rising above the sea horizon hides it: in those columns the rows just above the
    line are terrain and the line no edge, or another one (the terrain's own shore). A
    cloud edge above the horizon leaves it in view. On a ~384 px copy blurred by 1 px,
    with a = mean of the rows 2-4 above the line and b = of the rows 2-4 below, and A, B
    their medians over the agreeing columns (the sky and sea there), a rising column sees
    the horizon when |a - A| <= |B - A| / 4 (the same sky) and (b - a) has the sign of
    B - A and at least half its size (the same step); it is seen when most (over half) of
    the rising columns do: a low, distant coast sitting on the horizon hides it in some
    (one real infrared image: 58 % seen, 80 % asked for missed it). Fewer than 10 agreeing working columns, or 5 % of the width: not seen
    (nothing to compare with).
    """
    height, width = image.shape[:2]
    factor = work_factor(width, 384)
    small = cv2.GaussianBlur(grey_downscaled(image, factor, None), (0, 0), 1.0)

    def sides(columns):
        at = np.unique(np.clip(np.round((np.asarray(columns) + 0.5) / factor - 0.5).astype(int), 0,
                               small.shape[1] - 1))
        line = (np.interp(small_to_full(at, factor), sea.columns, sea.rows) + 0.5) / factor - 0.5

        def band(offsets):
            rows = np.clip(np.round(line[None, :] + np.asarray(offsets)[:, None]).astype(int), 0, small.shape[0] - 1)
            return small[rows, at[None, :]].mean(axis=0)

        return band([-4, -3, -2]), band([2, 3, 4])

    sky_open, sea_open = sides(agreeing)
    if sky_open.size < max(10, 0.05 * small.shape[1]) or len(rising) == 0:
        return False
    sky_level, step = float(np.median(sky_open)), float(np.median(sea_open)) - float(np.median(sky_open))
    if step == 0.0:
        return False
    above, below = sides(rising)
    same_sky = np.abs(above - sky_level) <= abs(step) / 4
    same_step = (below - above) * np.sign(step) >= abs(step) / 2
    return bool(np.mean(same_sky & same_step) > 0.5)


def _line_contrast(image: np.ndarray, sea: DetectedSkyline, columns: np.ndarray) -> float:
    """Median contrast across the line ``sea`` (any skyline) in ``columns`` (full-resolution), in noise
    standard deviations: |mean of 2-3 rows above - mean of 2-3 rows below| on a ~384 px
    copy blurred by 1 px, against the robust std of the copy's steps across columns."""
    height, width = image.shape[:2]
    factor = work_factor(width, 384)
    small = cv2.GaussianBlur(grey_downscaled(image, factor, None), (0, 0), 1.0)
    noise = max(noise_of(small), 1e-6)
    at = np.unique(np.clip(np.round((np.asarray(columns) + 0.5) / factor - 0.5).astype(int), 0, small.shape[1] - 1))
    if at.size == 0:
        return 0.0
    line = (np.interp(small_to_full(at, factor), sea.columns, sea.rows) + 0.5) / factor - 0.5

    def band(offsets):
        rows = np.clip(np.round(line[None, :] + np.asarray(offsets)[:, None]).astype(int), 0, small.shape[0] - 1)
        return small[rows, at[None, :]].mean(axis=0)

    return float(np.median(np.abs(band([-3, -2]) - band([2, 3])))) / noise
