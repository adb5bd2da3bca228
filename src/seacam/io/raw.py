"""Raw frames with a header file: ``NAME.raw`` (the frames one after another, no gaps)
and ``NAME.json`` beside it saying how to read them, as a thermal core's recorder writes
them (a FLIR Tau2 streams 14/16-bit counts)::

    {"format": "seacam-raw/1", "width": 640, "height": 512, "dtype": "uint16",
     "byte_order": "little", "frames": 2000, "header_bytes": 0, "frame_rate_hz": 9.0}

``dtype`` uint8 or uint16; ``byte_order`` "little" or "big"; ``frames`` may be left out
(then the file's size gives it); ``header_bytes`` skipped at the start (default 0);
``frame_rate_hz`` optional (frame times index / rate; without it the frames have no
time). :func:`seacam.io.frames.collect_frames` names frame ``i`` ``NAME.raw#i`` (as a
video's frames are); each is read alone (:func:`read_raw_frame`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from seacam.errors import BadInputError

__all__ = ["RAW_SUFFIX", "RAW_FORMAT", "raw_header", "read_raw_frame", "write_raw"]

RAW_SUFFIX = ".raw"
RAW_FORMAT = "seacam-raw/1"
_DTYPES = {"uint8": np.uint8, "uint16": np.uint16}


def raw_header(path: Path) -> dict:
    """The checked header of ``NAME.raw`` (from ``NAME.json``): width, height, dtype (a
    numpy dtype with its byte order), frames, header_bytes, frame_rate_hz (or None)."""
    path = Path(path)
    header_path = path.with_suffix(".json")
    try:
        record = json.loads(header_path.read_text())
    except FileNotFoundError:
        raise BadInputError("raw", f"has no header file {header_path.name} beside it", str(path)) from None
    except (OSError, ValueError) as error:
        raise BadInputError("raw header", f"not readable JSON ({error})", str(header_path)) from None
    if not isinstance(record, dict) or record.get("format", RAW_FORMAT) != RAW_FORMAT:
        raise BadInputError("format", f"must be {RAW_FORMAT!r}", str(header_path))

    def whole(key, default=None, low=0):
        value = record.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise BadInputError(key, f"must be a whole number >= {low}, got {value!r}", str(header_path))
        return value

    width, height = whole("width", low=1), whole("height", low=1)
    if record.get("dtype") not in _DTYPES:
        raise BadInputError("dtype", f"must be one of {', '.join(_DTYPES)}, got {record.get('dtype')!r}",
                            str(header_path))
    order = record.get("byte_order", "little")
    if order not in ("little", "big"):
        raise BadInputError("byte_order", f"must be 'little' or 'big', got {order!r}", str(header_path))
    dtype = np.dtype(_DTYPES[record["dtype"]]).newbyteorder("<" if order == "little" else ">")
    offset = whole("header_bytes", 0)
    frame_bytes = width * height * dtype.itemsize
    try:
        size = path.stat().st_size
    except OSError as error:
        raise BadInputError("raw", f"cannot be read ({error})", str(path)) from None
    if "frames" in record:
        frames = whole("frames", low=1)
        if offset + frames * frame_bytes > size:
            raise BadInputError("frames", f"{frames} frames of {width} x {height} {record['dtype']} need "
                                f"{offset + frames * frame_bytes} bytes, the file has {size}", str(path))
    else:
        frames, rest = divmod(size - offset, frame_bytes)
        if rest or frames < 1:
            raise BadInputError("raw", f"{size - offset} bytes are not whole {width} x {height} "
                                f"{record['dtype']} frames", str(path))
    rate = record.get("frame_rate_hz")
    if rate is not None and not (isinstance(rate, (int, float)) and not isinstance(rate, bool) and rate > 0):
        raise BadInputError("frame_rate_hz", f"must be > 0, got {rate!r}", str(header_path))
    return {"width": width, "height": height, "dtype": dtype, "frames": frames, "header_bytes": offset,
            "frame_rate_hz": None if rate is None else float(rate)}


def read_raw_frame(path: Path, index: int, header: dict | None = None) -> np.ndarray:
    """Frame ``index`` of a raw file as (height, width) in native byte order."""
    header = header or raw_header(path)
    if not 0 <= index < header["frames"]:
        raise BadInputError("raw", f"has no frame {index} (it has {header['frames']})", str(path))
    count = header["width"] * header["height"]
    offset = header["header_bytes"] + index * count * header["dtype"].itemsize
    with Path(path).open("rb") as stream:
        stream.seek(offset)
        data = np.frombuffer(stream.read(count * header["dtype"].itemsize), header["dtype"])
    if data.size != count:
        raise BadInputError("raw", f"frame {index} is cut short", str(path))
    return data.reshape(header["height"], header["width"]).astype(header["dtype"].newbyteorder("="))


def write_raw(path: Path, frames, frame_rate_hz: float | None = None, byte_order: str = "little") -> None:
    """Write 2-D uint8 or uint16 ``frames`` (all one shape and dtype) as ``NAME.raw`` and
    its ``NAME.json`` header (atomically)."""
    from seacam.io.atomic import atomic_write_bytes, atomic_write_text

    frames = [np.asarray(f) for f in frames]
    if not frames or any(f.shape != frames[0].shape or f.dtype != frames[0].dtype or f.ndim != 2 for f in frames):
        raise BadInputError("frames", "give at least one frame, all 2-D of one shape and dtype")
    name = frames[0].dtype.name
    if name not in _DTYPES:
        raise BadInputError("frames", f"must be uint8 or uint16, got {name}")
    dtype = np.dtype(name).newbyteorder("<" if byte_order == "little" else ">")
    path = Path(path)
    atomic_write_bytes(path, b"".join(f.astype(dtype).tobytes() for f in frames))
    header = {"format": RAW_FORMAT, "width": frames[0].shape[1], "height": frames[0].shape[0], "dtype": name,
              "byte_order": byte_order, "frames": len(frames), "header_bytes": 0}
    if frame_rate_hz is not None:
        header["frame_rate_hz"] = float(frame_rate_hz)
    atomic_write_text(path.with_suffix(".json"), json.dumps(header, indent=1) + "\n")
