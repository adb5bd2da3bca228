"""A simple, reusable camera sensor model: optics blur, read noise, quantisation.

The renderers produce a noise-free image of scene radiance as floats in [0, 1] (with
any lens distortion already applied geometrically, see :attr:`SensorModel.distortion`);
:meth:`SensorModel.apply` turns it into what the camera would record.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numba import njit

from seacam.errors import BadInputError
from seacam.geometry import Distortion
from seacam.validate import in_range

__all__ = ["SensorModel"]


@njit(cache=True)
def _quantise(signal, noise, full_scale, noise_scale, out):
    """out = round(clip(signal * full_scale + noise * noise_scale, 0, full_scale)), one pass."""
    with_noise = noise.shape[0] == signal.shape[0]
    for i in range(signal.shape[0]):
        value = signal[i] * full_scale + 0.5
        if with_noise:
            value += noise[i] * noise_scale
        if value < 0.0:
            value = 0.0
        elif value > full_scale:
            value = full_scale
        out[i] = int(value)  # value >= 0: truncation of value + 0.5 rounds half up


@dataclass(frozen=True)
class SensorModel:
    """What the sensor does to the ideal image.

    Attributes
    ----------
    noise_std : float
        Gaussian read noise, grey levels of an 8-bit scale (0-255), whatever ``bit_depth``.
    blur_sigma_px : float
        Standard deviation of the Gaussian point spread (optics, motion), pixels; 0 = none.
    distortion : Distortion or None
        Lens distortion the renderer applies to the image geometry (None = ideal pinhole).
        It overrides the camera spec's own distortion while rendering.
    bit_depth : int
        8 gives uint8; 9-16 give uint16 with full scale 2**bit_depth - 1.
    """

    noise_std: float = 2.0
    blur_sigma_px: float = 0.8
    distortion: Distortion | None = None
    bit_depth: int = 8

    def __post_init__(self):
        in_range("noise_std", self.noise_std, 0.0, 255.0)
        in_range("blur_sigma_px", self.blur_sigma_px, 0.0, 50.0)
        if int(self.bit_depth) != self.bit_depth or not 8 <= self.bit_depth <= 16:
            raise BadInputError("bit_depth", f"must be an integer in [8, 16], got {self.bit_depth!r}")

    @property
    def full_scale(self) -> int:
        return 2 ** int(self.bit_depth) - 1

    @property
    def dtype(self):
        return np.uint8 if self.bit_depth == 8 else np.uint16

    def apply(self, image_float: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Ideal radiance (H, W) or (H, W, C) floats in [0, 1] -> recorded integer image.

        Blur, then additive Gaussian noise, then rounding and clipping to the bit depth.
        Deterministic for a given ``rng`` state.
        """
        image = np.asarray(image_float)
        if image.ndim not in (2, 3):
            raise BadInputError("image_float", f"must be (H, W) or (H, W, C), got {image.shape}")
        work = image.astype(np.float32, copy=False)
        if self.blur_sigma_px > 0:
            # kernel out to 3.5 sigma; BORDER_REFLECT keeps the edges unbiased
            size = 2 * int(np.ceil(3.5 * self.blur_sigma_px)) + 1
            work = cv2.GaussianBlur(work, (size, size), self.blur_sigma_px,
                                    borderType=cv2.BORDER_REFLECT)
        else:
            work = work.copy()
        out = np.empty(work.shape, dtype=self.dtype)
        noise_scale = self.noise_std * self.full_scale / 255.0
        if self.noise_std > 0:
            noise = rng.standard_normal(work.size, dtype=np.float32)
        else:
            noise = np.zeros(1, dtype=np.float32)
        _quantise(work.reshape(-1), noise, float(self.full_scale), noise_scale, out.reshape(-1))
        return out
