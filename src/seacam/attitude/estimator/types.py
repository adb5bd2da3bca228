"""The estimator's configuration, its starting guess and its result (thesis 3.2.4)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.spatial.transform import Rotation

from seacam.errors import BadInputError
from seacam.geometry import camera_attitude
from seacam.validate import finite, in_range

__all__ = ["EstimateConfig", "AttitudeGuess", "AttitudeEstimate", "VERDICTS"]

VERDICTS = ("ok", "doubtful", "rejected")


@dataclass(frozen=True)
class EstimateConfig:
    """Settings of the skyline attitude estimator (defaults: the thesis's grids, 3.4).

    Grids (degrees): ``global_step_deg`` over 0-360; ``coarse_half_deg`` / ``coarse_step_deg``
    and ``fine_half_deg`` / ``fine_step_deg`` around the best. ``n_seeds``: how many
    distinct global minima get a coarse stage. ``n_iterations_global`` / ``_local``: roll and
    pitch updates per grid yaw (the thesis used 1). ``clip_px``: residual clip of the
    search's cost (None: 2% of the image height, >= 5 px). ``min_points``: fewest matched
    synthetic points for a candidate to count. ``robust_scale_px`` / ``robust_scale_sigmas``: the
    refinement's Cauchy-loss scale, at least robust_scale_px and robust_scale_sigmas times
    the starting residuals' robust sigma. ``uniqueness_exclusion_deg`` / ``min_yaw_uniqueness``: the yaw-uniqueness
    test. ``min_confidence``: detected columns below it are ignored. ``max_gap_px``: gaps
    in the detected skyline wider than this are not bridged (None: 3 x its median column
    spacing, >= 4 px). ``retrack_residual_px``: a tracked frame whose residual exceeds it
    is searched globally again (None: clip_px / 2). ``despike_columns`` / ``despike_px``:
    detected rows further than max(despike_px, 5 sigma) from the running median of this
    many columns are dropped (1: keep all). ``top_band_px``: the search charges a synthetic
    point that falls in the image where no skyline was found (this is how columns where
    the skyline is above the frame act as the inequality "the synthetic skyline is above
    the top edge"); within this band below the edge a skyline cannot be told from one just
    above it (the detector's top row), so points there are not charged.

    The refinement weighs each synthetic point by its expected error (a robust weighted
    least squares on residuals standardised by sigma_i relative to the median point):
    sigma_i^2 = detect_sigma_px^2 + (fy h_i / d_i)^2 px^2, the detected skyline's noise and
    the element's height error h_i seen from its distance d_i, with
    h_i^2 = (dsm_sigma_cells * cell)^2 + (dsm_roughness_factor * roughness_i)^2: a fraction
    of the DSM's cell (a coarse DSM cannot place a crest better) and the relief the DSM
    shows around the element (``Dsm.roughness_at_m``: where the grid is rough, the detail it
    misses is large). Both 0: equal weights. Sea-horizon points have no height error, so where the sea horizon is in view
    it carries roll and pitch; elements without a DSM cell (a render's exact ones) are
    weighed alike.

    The verdict (:attr:`AttitudeEstimate.verdict`, docs/attitude.md says how the values
    were chosen), against the residual the points' expected errors give, e = sqrt(2/pi) x
    the median of sqrt(detect_sigma_px^2 + (fy dsm_sigma_cells cell / d_i)^2) (the
    detection noise and the DSM's cell; the roughness term above ranks points, its scale is
    not calibrated): "rejected" when the residual exceeds max(``max_residual_px``,
    ``max_residual_ratio`` x e) and the median point is off by more than half the doubtful
    limit (a right fit with outliers on part of the skyline keeps a small median), or when
    more than ``max_above_frame_share`` of the synthetic points in the image fall in
    columns where the skyline is above the frame; "doubtful" when the residual exceeds
    max(``doubtful_residual_px``, ``doubtful_residual_ratio`` x e), fewer than
    ``doubtful_points`` points were used, the detected skyline covers less than
    ``min_skyline_share`` of the width, yaw was kept with a uniqueness below
    ``doubtful_yaw_uniqueness``, or yaw is not unique on a skyline that is mostly land
    (more than half of the points; on the open sea it cannot be). From the detected
    skyline's sides (:class:`~seacam.attitude.skyline.types.DetectedSkyline`, measured by
    the detector; a CSV skyline has neither): "rejected" when the image is rougher above
    the skyline than below by more than ``max_sky_roughness_ratio`` (the sky side is not
    sky: the photo is upside down, the estimate a fit of a mirrored skyline); "doubtful"
    when the residual exceeds ``doubtful_residual_px`` on a skyline whose weakest tenth has
    less than ``min_contrast_spread`` of the contrast of its strongest (haze: the far
    ridges fade, the detector may have followed nearer ones, and the residual such a slip
    leaves is no larger than what a coarse DSM allows).
    """

    global_step_deg: float = 1.0
    coarse_half_deg: float = 3.0
    coarse_step_deg: float = 0.1
    fine_half_deg: float = 0.2
    fine_step_deg: float = 0.005
    n_seeds: int = 3
    n_iterations_global: int = 3
    n_iterations_local: int = 1
    clip_px: float | None = None
    min_points: int = 10
    robust_scale_px: float = 1.5
    robust_scale_sigmas: float = 4.0
    refine: bool = True
    uniqueness_exclusion_deg: float = 3.0
    min_yaw_uniqueness: float = 0.3
    min_confidence: float = 0.0
    max_gap_px: float | None = None
    retrack_residual_px: float | None = None
    despike_columns: int = 9
    despike_px: float = 3.0
    top_band_px: float = 1.5
    max_residual_px: float = 5.0
    max_residual_ratio: float = 4.0
    doubtful_residual_px: float = 1.5
    doubtful_residual_ratio: float = 2.0
    doubtful_yaw_uniqueness: float = 0.6
    max_above_frame_share: float = 0.1
    doubtful_points: int = 30
    max_sky_roughness_ratio: float = 1.5
    min_contrast_spread: float = 0.5
    min_skyline_share: float = 0.25
    detect_sigma_px: float = 0.5
    dsm_sigma_cells: float = 0.25
    dsm_roughness_factor: float = 1.0

    def __post_init__(self):
        for name in ("global_step_deg", "coarse_step_deg", "fine_step_deg"):
            in_range(name, getattr(self, name), 1e-4, 30.0)
        for name in ("coarse_half_deg", "fine_half_deg", "uniqueness_exclusion_deg"):
            in_range(name, getattr(self, name), 0.0, 180.0)
        in_range("min_yaw_uniqueness", self.min_yaw_uniqueness, 0.0, 1.0)
        in_range("robust_scale_px", self.robust_scale_px, 1e-3, 1e4)
        in_range("robust_scale_sigmas", self.robust_scale_sigmas, 0.0, 1e4)
        in_range("despike_px", self.despike_px, 0.0, 1e6)
        in_range("top_band_px", self.top_band_px, 0.0, 100.0)
        in_range("max_residual_px", self.max_residual_px, 1e-3, 1e6)
        in_range("doubtful_residual_px", self.doubtful_residual_px, 1e-3, self.max_residual_px)
        in_range("max_residual_ratio", self.max_residual_ratio, 0.0, 1e6)
        in_range("doubtful_residual_ratio", self.doubtful_residual_ratio, 0.0, self.max_residual_ratio)
        in_range("doubtful_yaw_uniqueness", self.doubtful_yaw_uniqueness, 0.0, 1.0)
        in_range("max_above_frame_share", self.max_above_frame_share, 0.0, 1.0)
        in_range("min_skyline_share", self.min_skyline_share, 0.0, 1.0)
        in_range("max_sky_roughness_ratio", self.max_sky_roughness_ratio, 0.0, 1e6)
        in_range("min_contrast_spread", self.min_contrast_spread, 0.0, 1.0)
        in_range("detect_sigma_px", self.detect_sigma_px, 1e-3, 1e3)
        in_range("dsm_sigma_cells", self.dsm_sigma_cells, 0.0, 1e3)
        in_range("dsm_roughness_factor", self.dsm_roughness_factor, 0.0, 1e3)

        for name in ("n_seeds", "min_points", "despike_columns", "doubtful_points"):
            if int(getattr(self, name)) != getattr(self, name) or getattr(self, name) < 1:
                raise BadInputError(name, f"must be a positive integer, got {getattr(self, name)!r}")
        for name in ("n_iterations_global", "n_iterations_local"):
            if int(getattr(self, name)) != getattr(self, name) or getattr(self, name) < 0:
                raise BadInputError(name, f"must be an integer >= 0, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class AttitudeGuess:
    """Where the search starts: roll and pitch (e.g. from an IMU), and a yaw if known.

    ``yaw_deg=None``: global yaw search. A yaw with ``yaw_known=False``: tracking, i.e. the
    local stages around it (a sequence's previous estimate). ``yaw_known=True``: yaw held.
    """

    roll_deg: float = 0.0
    pitch_deg: float = 0.0
    yaw_deg: float | None = None
    yaw_known: bool = False

    def __post_init__(self):
        finite("roll_deg", self.roll_deg)
        in_range("pitch_deg", self.pitch_deg, -90.0, 90.0)
        if self.yaw_deg is not None:
            finite("yaw_deg", self.yaw_deg)
        elif self.yaw_known:
            raise BadInputError("yaw_deg", "must be given when yaw_known is True")

    @classmethod
    def from_estimate(cls, estimate: "AttitudeEstimate") -> "AttitudeGuess":
        """Start the next frame of a sequence from this one (global again if yaw was lost)."""
        yaw = estimate.yaw_deg if estimate.yaw_observable else None
        return cls(estimate.roll_deg, estimate.pitch_deg, yaw)


@dataclass(frozen=True)
class AttitudeEstimate:
    """One image's camera attitude (degrees, seacam's camera-attitude convention).

    ``yaw_deg`` is NaN when ``yaw_observable`` is False. ``residual_px``: mean distance of
    the synthetic to the detected skyline at the solution (e_skyline); ``n_points``: the
    synthetic points used; ``yaw_uniqueness``: 1 - e_best / e_alt (0 flat .. 1 unique; NaN
    when yaw was given); ``search_yaw_deg``: the yaw the search ended at, reported even when
    it is not trusted (for plots); ``mode``: "global", "tracking" or "known-yaw";
    ``seconds``: wall time of the estimate (skyline extraction excluded).

    The quality verdict, from what the estimator knows (thresholds in
    :class:`EstimateConfig`): ``verdict`` "ok", "doubtful" or "rejected" (a rejected
    result is a failed image, not an attitude), ``verdict_reason`` why ("" when ok; the
    reasons joined by "; "), ``expected_residual_px`` the residual e the points' expected
    errors give (:class:`EstimateConfig`), ``median_residual_px`` the
    median distance of the points, ``skyline_share`` the share of the image width with a detected skyline,
    ``above_frame_share`` the share of the synthetic points in the image that fall where
    the skyline was found above the frame, ``land_share`` the share of land (not sea
    horizon) points.
    """

    roll_deg: float
    pitch_deg: float
    yaw_deg: float
    residual_px: float
    n_points: int
    yaw_observable: bool
    yaw_uniqueness: float
    seconds: float
    search_yaw_deg: float
    mode: str
    verdict: str = "ok"
    verdict_reason: str = ""
    expected_residual_px: float = float("nan")
    median_residual_px: float = float("nan")
    skyline_share: float = float("nan")
    above_frame_share: float = 0.0
    land_share: float = float("nan")

    @property
    def ok(self) -> bool:
        """True unless the verdict is "rejected"."""
        return self.verdict != "rejected"

    @property
    def ned_from_camera(self) -> Rotation:
        """The estimated attitude as a rotation (with ``search_yaw_deg`` for the yaw)."""
        return camera_attitude(self.search_yaw_deg, self.pitch_deg, self.roll_deg)

    def as_row(self) -> dict:
        """A flat record for CSV/JSON: unobservable yaw is None (an empty field), not NaN."""
        return {
            "roll_deg": round(self.roll_deg, 6),
            "pitch_deg": round(self.pitch_deg, 6),
            "yaw_deg": round(self.yaw_deg, 6) if self.yaw_observable else None,
            "residual_px": round(self.residual_px, 4),
            "n_points": int(self.n_points),
            "yaw_observable": bool(self.yaw_observable),
            "yaw_uniqueness": None if not math.isfinite(self.yaw_uniqueness) else round(self.yaw_uniqueness, 4),
            "seconds": round(self.seconds, 5),
            "verdict": self.verdict,
            "verdict_reason": self.verdict_reason,
        }
