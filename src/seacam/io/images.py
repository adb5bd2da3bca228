"""Reading camera images from files, with errors that name the file."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from seacam.errors import BadInputError

__all__ = ["read_image"]


def read_image(path: Path, size: tuple[int, int] | None = None) -> np.ndarray:
    """An image as stored (grey, BGR or BGRA; 8 or 16 bit); BadInputError naming the file if
    it is missing, unreadable or not ``size`` = (width, height)."""
    path = Path(path)
    if not path.is_file():
        raise BadInputError("image", "file not found", str(path))
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise BadInputError("image", "not a readable image", str(path))
    if size is not None and (image.shape[1], image.shape[0]) != tuple(size):
        raise BadInputError("image", f"is {image.shape[1]} x {image.shape[0]} px, the camera is "
                            f"{size[0]} x {size[1]} px", str(path))
    return image
