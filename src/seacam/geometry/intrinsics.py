"""Pinhole intrinsics (thesis eq. 3.3) and Brown-Conrady lens distortion (OpenCV's model).

Pixel coordinates are (u, v) = (column, row) with the centre of the top-left pixel at
(0, 0), as OpenCV. Normalised coordinates are (x/z, y/z) in the camera frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from seacam.errors import BadInputError
from seacam.validate import finite, positive, points_array

__all__ = ["Intrinsics", "Distortion"]

# Iterating to convergence: OpenCV's default of 5 fixed iterations leaves pixel-level
# errors towards the corners of a strongly distorted lens.
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-13)  # normalised units


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole camera matrix K of eq. 3.3 and the sensor size.

    Attributes: fx, fy (focal lengths, px), cx, cy (principal point, px), skew (K[0, 1],
    px), width, height (image size, px).
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    skew: float = 0.0

    def __post_init__(self):
        positive("fx_px", self.fx)
        positive("fy_px", self.fy)
        finite("cx_px", self.cx)
        finite("cy_px", self.cy)
        finite("skew", self.skew)
        for name, value in (("width_px", self.width), ("height_px", self.height)):
            if int(value) != value or value <= 0:
                raise BadInputError(name, f"must be a positive integer, got {value!r}")

    @classmethod
    def from_datasheet(
        cls, width_px: int, height_px: int, pixel_pitch_um: float, focal_length_mm: float
    ) -> "Intrinsics":
        """Square pixels, principal point at the image centre, no skew."""
        pitch_mm = positive("pixel_pitch_um", pixel_pitch_um) * 1e-3
        f_px = positive("focal_length_mm", focal_length_mm) / pitch_mm
        return cls(
            fx=f_px,
            fy=f_px,
            cx=(width_px - 1) / 2.0,
            cy=(height_px - 1) / 2.0,
            width=int(width_px),
            height=int(height_px),
        )

    @classmethod
    def from_field_of_view(
        cls, width_px: int, height_px: int, hfov_deg: float, vfov_deg: float
    ) -> "Intrinsics":
        """Focal lengths from a data sheet's angles of view (edge to edge of the image)."""
        fx = (width_px / 2.0) / math.tan(math.radians(positive("hfov_deg", hfov_deg)) / 2.0)
        fy = (height_px / 2.0) / math.tan(math.radians(positive("vfov_deg", vfov_deg)) / 2.0)
        return cls(fx, fy, (width_px - 1) / 2.0, (height_px - 1) / 2.0, int(width_px), int(height_px))

    @property
    def matrix(self) -> np.ndarray:
        """K, shape (3, 3)."""
        return np.array(
            [[self.fx, self.skew, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]]
        )

    @property
    def fov_deg(self) -> tuple[float, float]:
        """Horizontal and vertical angle of view through the principal point, degrees."""
        h = math.atan((self.cx + 0.5) / self.fx) + math.atan((self.width - 0.5 - self.cx) / self.fx)
        v = math.atan((self.cy + 0.5) / self.fy) + math.atan((self.height - 0.5 - self.cy) / self.fy)
        return math.degrees(h), math.degrees(v)

    def pixel_angle_rad(self) -> float:
        """Angle one pixel subtends at the image centre, eq. 3.8: 2 atan(d_px / 2f)."""
        return 2.0 * math.atan(1.0 / (2.0 * math.sqrt(self.fx * self.fy)))

    def nadir_footprint_m(self, altitude_m: float) -> tuple[float, float]:
        """(across_m, along_m): the image's width and height on flat sea seen straight down
        from ``altitude_m`` (pinhole, no earth curvature; see Camera for the general case)."""
        altitude = positive("altitude_m", altitude_m)
        return altitude * self.width / self.fx, altitude * self.height / self.fy

    def scaled(self, factor: float) -> "Intrinsics":
        """The same lens on an image resampled by ``factor`` (0.5: half the pixels per side)."""
        factor = positive("factor", factor)
        return Intrinsics(
            fx=self.fx * factor,
            fy=self.fy * factor,
            cx=(self.cx + 0.5) * factor - 0.5,
            cy=(self.cy + 0.5) * factor - 0.5,
            width=int(round(self.width * factor)),
            height=int(round(self.height * factor)),
            skew=self.skew * factor,
        )

    def pixels_to_normalized(self, pixels: np.ndarray) -> np.ndarray:
        """Undistorted pixels (N, 2) -> normalised coordinates (N, 2), inverse of K."""
        pixels = points_array("pixels", pixels, 2)
        y = (pixels[:, 1] - self.cy) / self.fy
        x = (pixels[:, 0] - self.cx - self.skew * y) / self.fx
        return np.column_stack([x, y])

    def normalized_to_pixels(self, normalized: np.ndarray) -> np.ndarray:
        """Normalised coordinates (N, 2) -> undistorted pixels (N, 2)."""
        normalized = points_array("normalized", normalized, 2)
        u = self.fx * normalized[:, 0] + self.skew * normalized[:, 1] + self.cx
        v = self.fy * normalized[:, 1] + self.cy
        return np.column_stack([u, v])

    def contains(self, pixels: np.ndarray, margin_px: float = 0.0) -> np.ndarray:
        """True where a pixel (N, 2) lies on the sensor (edges at -0.5 and size - 0.5)."""
        pixels = points_array("pixels", pixels, 2)
        u, v = pixels[:, 0], pixels[:, 1]
        with np.errstate(invalid="ignore"):
            return (
                (u >= -0.5 - margin_px)
                & (u <= self.width - 0.5 + margin_px)
                & (v >= -0.5 - margin_px)
                & (v <= self.height - 0.5 + margin_px)
            )


@dataclass(frozen=True)
class Distortion:
    """Brown-Conrady coefficients in OpenCV's order (k1, k2, p1, p2, k3); zero is no lens error."""

    k1: float = 0.0
    k2: float = 0.0
    p1: float = 0.0
    p2: float = 0.0
    k3: float = 0.0
    coefficients: np.ndarray = field(init=False, repr=False, compare=False)
    max_radius: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        values = [finite(name, getattr(self, name)) for name in ("k1", "k2", "p1", "p2", "k3")]
        object.__setattr__(self, "coefficients", np.array(values))
        object.__setattr__(self, "max_radius", self._monotonic_radius())

    def _monotonic_radius(self) -> float:
        """Normalised radius up to which the radial model r (1 + k1 r^2 + k2 r^4 + k3 r^6)
        still grows. Beyond it the polynomial folds back, so rays far outside the field of
        view would land inside the image: they are treated as not imaged (NaN)."""
        r = np.linspace(0.0, 20.0, 200001)
        r2 = r * r
        derivative = 1 + 3 * self.k1 * r2 + 5 * self.k2 * r2**2 + 7 * self.k3 * r2**3
        bad = np.nonzero(derivative <= 0)[0]
        return float(r[bad[0]]) if len(bad) else math.inf

    @property
    def is_zero(self) -> bool:
        return not np.any(self.coefficients)

    def distort(self, normalized: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
        """Ideal normalised coordinates (N, 2) -> observed (distorted) pixels (N, 2).

        OpenCV's model evaluated in closed form with numpy: cv2.projectPoints computes the
        same polynomial (pinned to 1e-9 px by a test) but is ~15x slower on many points.
        Rays beyond the fold of the radial polynomial give NaN.
        """
        normalized = points_array("normalized", normalized, 2)
        if self.is_zero:
            return intrinsics.normalized_to_pixels(normalized)
        x, y = normalized[:, 0], normalized[:, 1]
        r2 = x * x + y * y
        with np.errstate(invalid="ignore"):
            radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3))
            xd = x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x)
            yd = y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y
            beyond = ~(r2 < self.max_radius**2)
        distorted = np.column_stack([xd, yd])
        distorted[beyond] = np.nan
        return intrinsics.normalized_to_pixels(distorted)

    def undistort(self, pixels: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
        """Observed pixels (N, 2) -> ideal normalised coordinates (N, 2), iterated to 1e-13.

        A pixel no ray of the lens model reaches (beyond the fold of a strong barrel
        distortion) gives NaN: the result is checked by distorting it back, and kept only
        if that lands within 1e-3 px (typically 1e-7 px; slower convergence near a fold).
        """
        pixels = points_array("pixels", pixels, 2)
        if self.is_zero:
            return intrinsics.pixels_to_normalized(pixels)
        good = np.isfinite(pixels).all(axis=1)
        out = np.full_like(pixels, np.nan)
        if good.any():
            # K applied by hand (OpenCV's point functions ignore the skew K[0, 1])
            distorted = intrinsics.pixels_to_normalized(pixels[good])
            ideal = cv2.undistortPoints(
                distorted.reshape(-1, 1, 2), np.eye(3), self.coefficients, criteria=_UNDISTORT_CRITERIA
            )
            out[good] = ideal.reshape(-1, 2)
            check = self.distort(out, intrinsics)
            with np.errstate(invalid="ignore"):
                wrong = ~(np.linalg.norm(check - pixels, axis=1) < 1e-3)
            out[wrong] = np.nan
        return out
