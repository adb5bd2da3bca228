"""What a skyline detector returns and how it is configured (thesis 3.2.2)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from seacam.errors import BadInputError

__all__ = ["DetectedSkyline", "SkylineDetectConfig", "no_skyline", "METHODS", "AUTO_AGREE_PX", "AUTO_ABOVE_FRAME_SHARE", "AUTO_BELOW_SHARE"]

METHODS = ("auto", "threshold", "sea")
AUTO_AGREE_PX = 3.0
AUTO_ABOVE_FRAME_SHARE = 0.02  # terrain above the frame in more columns than this: no sea line
AUTO_BELOW_SHARE = 0.05  # the thesis skyline below the sea line here (and more than above): the sea line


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
    above_frame_columns : (K,) float64
        Image columns where the terrain rises above the top edge (the top rows are already
        terrain): no skyline row there, but the inequality "the skyline is above row
        -0.5" (the top edge). These columns are not in ``columns``.
    sky_roughness_ratio : float
        The image's roughness just above the skyline over that just below it
        (:func:`seacam.attitude.skyline.image.skyline_sides`): below 1 with the sky above,
        above 1 upside down. NaN when not measured (a skyline read from a CSV).
    contrast_spread : float
        The weakest tenth of the columns' contrast across the skyline over the strongest
        tenth's (low in haze). NaN when not measured.
    """

    columns: np.ndarray
    rows: np.ndarray
    confidence: np.ndarray
    method: str
    quality: float = 1.0
    above_frame_columns: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sky_roughness_ratio: float = math.nan
    contrast_spread: float = math.nan

    @property
    def above_frame_fraction(self) -> float:
        """Share of the image columns where the skyline is above the frame."""
        n = self.columns.size + self.above_frame_columns.size
        return float(self.above_frame_columns.size / n) if n else 0.0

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
    auto_below_sea_probability : float
        ... or this, where the thesis skyline lies below the sea line (see
        :func:`detect_skyline`): a straight line cut through a terrain skyline scores
        ~1e-4, real infrared horizons the ranker is unsure of 0.02-0.2.
    auto_edge_spread : float
        ... or a sea line whose contrast holds along its width (its weakest tenth of columns
        at least this share of its strongest tenth's, ``DetectedSkyline.contrast_spread``):
        a straight line cut through a terrain skyline runs in plain sky or terrain over part
        of it (0-0.27 on rendered mountain photos), a sea horizon is an edge everywhere.
    noise_floor : float
        The automatic threshold is at least this many standard deviations of the steps that
        noise alone makes (estimated from neighbouring columns), so pure noise has no skyline.
    sea_min_significance : float
        A sea-horizon line's kink must exceed this many times the kink that pixel noise alone
        gives a full-width profile (real IR horizons: 32 and up; noise images: below 5).
    above_frame_share : float
        The thesis method marks a column "skyline above the frame" when its top rows are at
        least this share of the way from the sky's brightness (top rows of the columns with
        a clear skyline) to the terrain's (just below that skyline).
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
    auto_below_sea_probability: float = 0.01
    auto_edge_spread: float = 0.3
    noise_floor: float = 5.0
    sea_min_significance: float = 8.0
    above_frame_share: float = 0.5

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

