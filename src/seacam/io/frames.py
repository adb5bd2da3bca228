"""The frames a command works through: image files, the images of a folder, the frames of
a video, each with a name, a time where the input has one, and a loader.

- A folder means the images directly inside it, in plain name order (Python's string
  order of the file names: ``img10.png`` sorts before ``img2.png``; number frames with
  leading zeros). Other files in it are ignored.
- A video (OpenCV ``VideoCapture``) is its frames, named ``<video>#<index>`` (index from
  0), timed by the container (``CAP_PROP_POS_MSEC``) or, where it gives none, index / fps.
- ``NAME.raw`` is raw frames described by ``NAME.json`` (:mod:`seacam.io.raw`), named
  ``NAME.raw#<index>`` like a video's.
- An image is checked before it is decoded: a header claiming more than
  :data:`MAX_PIXELS` pixels is refused; a JPEG or PNG whose end marker is missing
  (a truncated file, which decoders quietly fill with grey) is refused at load.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

from seacam.errors import BadInputError
from seacam.io.images import read_image
from seacam.io.raw import RAW_SUFFIX, raw_header, read_raw_frame

__all__ = ["Frame", "collect_frames", "check_image_file", "IMAGE_SUFFIXES", "VIDEO_SUFFIXES", "MAX_PIXELS"]

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp", ".pgm", ".ppm", ".webp")
VIDEO_SUFFIXES = (".avi", ".mp4", ".mov", ".mkv", ".m4v", ".mpg", ".mpeg", ".webm", ".wmv")
MAX_PIXELS = 1 << 28  # 268 Mpx: far above any camera here, far below a decompression bomb
_PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"


@dataclass(frozen=True)
class Frame:
    """One frame: ``name`` (file name or ``<video>#<index>``), ``time_s`` (seconds from the
    video's start; None for an image), ``path`` and ``load()`` giving the image as stored
    (grey, BGR or BGRA)."""

    name: str
    time_s: float | None
    path: Path
    load: Callable[[], np.ndarray]


def check_image_file(path: Path) -> tuple[int, int]:
    """(width, height) of an image from its header; BadInputError naming the file if it is
    not an image, claims more than :data:`MAX_PIXELS` pixels, or is a truncated JPEG/PNG."""
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with Image.open(path) as image:  # reads the header only
                width, height = image.size
                kind = image.format
    except Image.DecompressionBombError:
        raise BadInputError("image", f"claims more than {MAX_PIXELS} pixels", str(path)) from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as error:
        raise BadInputError("image", f"not a readable image ({error})", str(path)) from None
    if width * height > MAX_PIXELS:
        raise BadInputError("image", f"claims {width} x {height} px, more than {MAX_PIXELS} pixels", str(path))
    if kind in ("JPEG", "PNG", "MPO"):
        with path.open("rb") as stream:
            stream.seek(max(0, path.stat().st_size - 4096))
            tail = stream.read().rstrip(b"\x00")  # some cameras pad after the end marker
        ends = tail.endswith(_PNG_END) if kind == "PNG" else tail.endswith(b"\xff\xd9")
        if not ends:
            raise BadInputError("image", f"truncated {kind} file (no end marker)", str(path))
    return width, height


def _load_image(path: Path) -> np.ndarray:
    check_image_file(path)
    return read_image(path)


def _load_video_frame(path: Path, index: int) -> np.ndarray:
    capture = cv2.VideoCapture(str(path))
    try:
        capture.set(cv2.CAP_PROP_POS_FRAMES, index)
        ok, image = capture.read()
    finally:
        capture.release()
    if not ok or image is None:
        raise BadInputError("video", f"frame {index} cannot be read", str(path))
    return image


def _video_frames(path: Path, max_frames: int) -> list[Frame]:
    capture = cv2.VideoCapture(str(path))
    try:
        if not capture.isOpened():
            raise BadInputError("video", "not a readable video", str(path))
        fps = capture.get(cv2.CAP_PROP_FPS)
        times = []
        while capture.grab():
            if len(times) >= max_frames:
                raise BadInputError("video", f"has more than {max_frames} frames", str(path))
            times.append(capture.get(cv2.CAP_PROP_POS_MSEC) * 1e-3)
    finally:
        capture.release()
    if not times:
        raise BadInputError("video", "has no frames", str(path))
    times = np.array(times)
    # a container without timestamps reports 0 (or the time after the frame): use index / fps
    if not (np.diff(times) > 0).all() or times[0] != 0.0:
        if not fps > 0:
            raise BadInputError("video", "gives neither frame times nor a frame rate", str(path))
        times = np.arange(len(times)) / fps
    return [Frame(f"{path.name}#{i}", float(t), path, partial(_load_video_frame, path, i)) for i, t in enumerate(times)]


def _raw_frames(path: Path, max_frames: int) -> list[Frame]:
    """The frames of ``NAME.raw`` with its ``NAME.json`` header (:mod:`seacam.io.raw`)."""
    header = raw_header(path)
    if header["frames"] > max_frames:
        raise BadInputError("raw", f"has more than {max_frames} frames", str(path))
    rate = header["frame_rate_hz"]
    return [Frame(f"{path.name}#{i}", None if rate is None else i / rate, path,
                  partial(read_raw_frame, path, i, header)) for i in range(header["frames"])]


def collect_frames(inputs, max_frames: int = 1_000_000, field: str = "INPUTS") -> list[Frame]:
    """The frames of the command line's positional inputs, in the order given: an image
    file, a folder (its images in plain name order), or a video (its frames in order).

    Images are checked (:func:`check_image_file`) here, before any is decoded.
    """
    frames: list[Frame] = []
    for item in inputs:
        path = Path(item)
        if path.is_dir():
            images = sorted((p for p in path.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES),
                            key=lambda p: p.name)
            if not images:
                raise BadInputError(field, "folder holds no images", str(path))
            members = images
        elif path.is_file():
            members = [path]
        else:
            raise BadInputError(field, "no such file or folder", str(path))
        for member in members:
            if member.suffix.lower() in VIDEO_SUFFIXES:
                frames += _video_frames(member, max_frames - len(frames))
            elif member.suffix.lower() == RAW_SUFFIX:
                frames += _raw_frames(member, max_frames - len(frames))
            else:
                check_image_file(member)
                frames.append(Frame(member.name, None, member, partial(_load_image, member)))
            if len(frames) > max_frames:
                raise BadInputError(field, f"more than {max_frames} frames")
    if not frames:
        raise BadInputError(field, "give at least one image, folder or video")
    return frames
