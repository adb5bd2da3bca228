"""Pinhole intrinsics (thesis eq. 3.3) and Brown-Conrady lens distortion (OpenCV's model).

Pixel coordinates are (u, v) = (column, row) with the centre of the top-left pixel at
(0, 0), as OpenCV. Normalised coordinates are (x/z, y/z) in the camera frame.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from seacam.errors import BadInputError
from seacam.geometry.projection import distort_kernel, lens_array, undistort_kernel
from seacam.validate import finite, in_range, positive, points_array

__all__ = ["Intrinsics", "Distortion", "MIN_FOV_DEG", "MAX_FOV_DEG"]

# A pinhole's angle of view: below 180 deg (at 180 the focal length is 0), and not so
# narrow that a pixel's angle underflows the arithmetic of a projection.
MIN_FOV_DEG = 1e-4
MAX_FOV_DEG = 175.0


def _across(k) -> tuple[float, float]:
    """Tangents of the angles from the principal point to the left and right edges."""
    return (k.cx + 0.5) / k.fx, (k.width - 0.5 - k.cx) / k.fx


def _down(k) -> tuple[float, float]:
    """Tangents of the angles from the principal point to the top and bottom edges."""
    return (k.cy + 0.5) / k.fy, (k.height - 0.5 - k.cy) / k.fy


@contextmanager
def _renamed(fields: dict):
    """Re-raise a BadInputError about an internal field under the user's field name."""
    try:
        yield
    except BadInputError as error:
        if error.field not in fields:
            raise
        raise BadInputError(fields[error.field], error.problem, error.where) from None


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
        for name, (low, high) in (("fx_px", _across(self)), ("fy_px", _down(self))):
            fov = math.degrees(math.atan(low) + math.atan(high))
            if not MIN_FOV_DEG <= fov <= MAX_FOV_DEG:
                raise BadInputError(name, f"gives a {fov:.4g} deg angle of view ({name} = {getattr(self, name[:2]):.4g}); "
                                    f"a pinhole camera sees between {MIN_FOV_DEG:g} and {MAX_FOV_DEG:g} deg")

    @classmethod
    def from_datasheet(
        cls, width_px: int, height_px: int, pixel_pitch_um: float, focal_length_mm: float
    ) -> "Intrinsics":
        """Square pixels, principal point at the image centre, no skew."""
        pitch_mm = positive("pixel_pitch_um", pixel_pitch_um) * 1e-3
        f_px = positive("focal_length_mm", focal_length_mm) / pitch_mm
        with _renamed({"fx_px": "focal_length_mm", "fy_px": "focal_length_mm"}):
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
        fx = (width_px / 2.0) / math.tan(math.radians(in_range("hfov_deg", hfov_deg, 0.0, 180.0)) / 2.0)
        fy = (height_px / 2.0) / math.tan(math.radians(in_range("vfov_deg", vfov_deg, 0.0, 180.0)) / 2.0)
        with _renamed({"fx_px": "hfov_deg", "fy_px": "vfov_deg"}):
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
        (left, right), (top, bottom) = _across(self), _down(self)
        return math.degrees(math.atan(left) + math.atan(right)), math.degrees(math.atan(top) + math.atan(bottom))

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
        return _NO_DISTORTION.undistort(pixels, self)

    def normalized_to_pixels(self, normalized: np.ndarray) -> np.ndarray:
        """Normalised coordinates (N, 2) -> undistorted pixels (N, 2)."""
        return _NO_DISTORTION.distort(normalized, self)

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

        OpenCV's model (pinned to cv2.projectPoints by a test) in the compiled lens kernel
        (:mod:`seacam.geometry.projection`). Rays beyond the fold of the radial polynomial
        give NaN.
        """
        normalized = np.ascontiguousarray(points_array("normalized", normalized, 2))
        out = np.empty_like(normalized)
        distort_kernel(normalized, lens_array(intrinsics, self), out)
        return out

    def undistort(self, pixels: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
        """Observed pixels (N, 2) -> ideal normalised coordinates (N, 2), by Newton's
        method to convergence (1e-14 in normalised units).

        A pixel no ray of the lens model reaches (beyond the fold of a strong barrel
        distortion) gives NaN: a point that has not converged is kept only if distorting
        it back lands within 1e-3 px, and only inside the fold.
        """
        pixels = np.ascontiguousarray(points_array("pixels", pixels, 2))
        out = np.empty_like(pixels)
        undistort_kernel(pixels, lens_array(intrinsics, self), out)
        return out


_NO_DISTORTION = Distortion()
