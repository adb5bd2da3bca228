"""Video out and video compression of rendered frames.

The 16 -> 8 bit display mapping of thermal frames (:func:`display_range`,
:func:`to_display`): counts between two grey levels of a frame map linearly to 0-255. A
video (:func:`write_video`) takes the first frame's 0.5 and 99.5 % levels for all frames
(no flicker); the compression model takes each frame's own smallest and largest count,
as a camera's automatic gain control does before its video encoder (without clipping,
so a hot object keeps its counts).

Compression (:class:`Compression`, the ``[camera] compression`` of a scene): each frame
is encoded and decoded by OpenCV (``cv2.imencode``/``cv2.imdecode``). ``codec = "mjpeg"``
is exactly what an MJPEG stream carries, a JPEG per frame at ``quality`` (1-100): its
8 x 8 block artefacts and chroma subsampling. There is no inter-frame (H.264) model: a
per-frame JPEG keeps every frame independent of the others, so a frame renders to the
same bytes alone or in a sequence. A thermal frame is compressed as its 8-bit display
image (what a video link carries) and mapped back to counts with the same range, so it
keeps 16-bit raw counts with the display's 8-bit steps and the encoder's artefacts.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from seacam.errors import BadInputError

__all__ = ["Compression", "CODECS", "compress", "display_range", "to_display", "write_video"]

CODECS = ("mjpeg",)


@dataclass(frozen=True)
class Compression:
    """Per-frame video compression: ``codec`` (only "mjpeg": one JPEG per frame) at
    ``quality`` 1 (worst) to 100 (best)."""

    codec: str = "mjpeg"
    quality: int = 75

    def __post_init__(self):
        if self.codec not in CODECS:
            raise BadInputError("camera.compression.codec", f"must be one of {', '.join(CODECS)}, got {self.codec!r}")
        if int(self.quality) != self.quality or not 1 <= self.quality <= 100:
            raise BadInputError("camera.compression.quality", f"must be an integer in [1, 100], got {self.quality!r}")


def display_range(image: np.ndarray, clip_fraction: float = 0.005) -> tuple[float, float]:
    """The counts (low, high) that map to 0 and 255: the ``clip_fraction`` and
    1 - ``clip_fraction`` grey levels (0: the smallest and largest count)."""
    low, high = np.percentile(image, [100.0 * clip_fraction, 100.0 * (1.0 - clip_fraction)])
    return float(low), float(max(high, low + 1.0))


def to_display(image: np.ndarray, limits: tuple[float, float]) -> np.ndarray:
    """16-bit counts (H, W) -> 8-bit display grey levels, linear between ``limits``, clipped."""
    low, high = limits
    return np.clip(np.rint((image.astype(np.float32) - low) * (255.0 / (high - low))), 0, 255).astype(np.uint8)


def _jpeg_round_trip(image8: np.ndarray, quality: int) -> np.ndarray:
    ok, encoded = cv2.imencode(".jpg", image8, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise BadInputError("camera.compression", "OpenCV could not encode the frame as JPEG")
    return cv2.imdecode(encoded, cv2.IMREAD_UNCHANGED)


def compress(image: np.ndarray, compression: Compression | None) -> np.ndarray:
    """The frame as the decoder gives it back: ``image`` (H, W, 3) uint8 RGB or (H, W)
    uint16 counts, encoded and decoded; the same dtype and shape. None: unchanged."""
    if compression is None:
        return image
    if image.dtype == np.uint8:
        bgr = image[:, :, ::-1] if image.ndim == 3 else image
        decoded = _jpeg_round_trip(np.ascontiguousarray(bgr), compression.quality)
        return np.ascontiguousarray(decoded[:, :, ::-1]) if image.ndim == 3 else decoded
    limits = display_range(image, 0.0)  # no clipping: the hot objects keep their counts
    decoded = _jpeg_round_trip(to_display(image, limits), compression.quality).astype(np.float32)
    low, high = limits
    counts = low + decoded * ((high - low) / 255.0)
    return np.clip(np.rint(counts), 0, np.iinfo(image.dtype).max).astype(image.dtype)


def write_video(frame_paths: list[Path], video_path: Path, fps: float) -> None:
    """An MP4 (OpenCV's mp4v, 8 bit) of the frame files in order; 16-bit thermal frames
    by the first frame's :func:`display_range`, the same for every frame. Written to a
    temporary file beside it, then renamed (a stopped write leaves no half video)."""
    writer, limits = None, None
    partial = video_path.with_name(f".{video_path.stem}.partial{video_path.suffix}")
    try:
        for path in frame_paths:
            image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
            if image is None:
                raise BadInputError("--video", f"cannot read the frame {path}")
            if image.dtype == np.uint16:
                limits = display_range(image) if limits is None else limits
                image = to_display(image, limits)
            if image.ndim == 2:
                image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
            if writer is None:
                video_path.parent.mkdir(parents=True, exist_ok=True)
                writer = cv2.VideoWriter(str(partial), cv2.VideoWriter_fourcc(*"mp4v"), fps,
                                         (image.shape[1], image.shape[0]))
                if not writer.isOpened():
                    raise BadInputError("--video", f"OpenCV cannot write {video_path}")
            writer.write(image)
    finally:
        if writer is not None:
            writer.release()
    if writer is None:
        raise BadInputError("--video", "no frames to write")
    os.replace(partial, video_path)
