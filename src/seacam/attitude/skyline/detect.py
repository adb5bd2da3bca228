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
from seacam.attitude.skyline.threshold import threshold_skyline
from seacam.attitude.skyline.types import (AUTO_ABOVE_FRAME_SHARE, AUTO_AGREE_PX, DetectedSkyline,
                                           SkylineDetectConfig, no_skyline)
from seacam.errors import BadInputError

__all__ = ["detect_skyline"]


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

    Before those: where the thesis method finds terrain above the frame (in more than
    ``AUTO_ABOVE_FRAME_SHARE`` of the columns), no sea horizon can be seen there, so a
    line the sea method found is on the terrain or the sky: "threshold".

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
    if thesis.above_frame_fraction > AUTO_ABOVE_FRAME_SHARE:
        return thesis  # terrain above the frame: a sea horizon is hidden behind it
    sea_rows = np.interp(thesis.columns, sea.columns, sea.rows)
    below = np.mean(thesis.rows > sea_rows + AUTO_AGREE_PX)
    above = np.mean(thesis.rows < sea_rows - AUTO_AGREE_PX)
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

