"""The pose a drone photo carries in its own metadata: EXIF GPS tags and the XMP packet
of DJI cameras.

- Position: EXIF ``GPSLatitude``/``GPSLongitude`` with their N/S, E/W references (else
  DJI's ``drone-dji:GpsLatitude``/``GpsLongitude``).
- Height (``height="absolute"``, the default): DJI's ``drone-dji:AbsoluteAltitude``, else
  EXIF ``GPSAltitude`` with ``GPSAltitudeRef`` (1: below sea level). Both are read as
  metres above mean sea level, which is what EXIF defines ``GPSAltitude`` to be and what
  DJI's consumer drones write (an EGM96 height, from GPS and barometer). Some DJI RTK
  models write an ellipsoidal height there instead, tens of metres off: for them, or
  whenever the absolute height is poor, use ``height="relative"``: DJI's
  ``RelativeAltitude`` (above the take-off point) plus ``takeoff_alt_m``, the take-off
  point's height above the sea (0 for a launch from the water line, a deck's height from
  a ship).
- Attitude: DJI's ``GimbalRollDegree``, ``GimbalPitchDegree``, ``GimbalYawDegree``: the
  gimbal's attitude in NED, which is the camera attitude of thesis eq. 3.7 (yaw = heading of
  the optical axis, pitch = its elevation, -90 at nadir, roll about it).
- Time: EXIF ``DateTimeOriginal`` + ``SubSecTimeOriginal``, in the zone of
  ``OffsetTimeOriginal`` where given, else read as UTC; seconds since 1970-01-01 UTC.
"""

from __future__ import annotations

import math
import re
import warnings
import xml.etree.ElementTree as ElementTree
from datetime import datetime, timedelta, timezone
from pathlib import Path

from seacam.errors import BadInputError
from seacam.io.poses import Pose, PoseTable

__all__ = ["read_photo_pose", "read_photo_poses", "read_xmp", "DJI_NAMESPACE"]

DJI_NAMESPACE = "http://www.dji.com/drone-dji/1.0/"
_GPS_IFD, _EXIF_IFD = 0x8825, 0x8769
_DATETIME_ORIGINAL, _SUBSEC_ORIGINAL, _OFFSET_ORIGINAL = 0x9003, 0x9291, 0x9011
_XMP = re.compile(rb"<x:xmpmeta.*?</x:xmpmeta>", re.DOTALL)


def read_xmp(data: bytes, where: str) -> dict[str, str]:
    """The DJI fields (local name -> text) of the XMP packet in a file's bytes; {} if none."""
    match = _XMP.search(data)
    if match is None:
        return {}
    try:
        root = ElementTree.fromstring(match.group(0))
    except ElementTree.ParseError as error:
        raise BadInputError("--photo", f"malformed XMP packet ({error})", where) from None
    prefix = "{" + DJI_NAMESPACE + "}"
    fields = {}
    for element in root.iter():
        for key, value in element.attrib.items():  # rdf:Description attributes
            if key.startswith(prefix):
                fields[key[len(prefix):]] = value.strip()
        if element.tag.startswith(prefix) and element.text:  # or child elements
            fields[element.tag[len(prefix):]] = element.text.strip()
    return fields


def read_photo_pose(path: Path, height: str = "absolute", takeoff_alt_m: float = 0.0) -> Pose:
    """The pose of one photo from its EXIF/XMP tags (see the module's notes on heights)."""
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise BadInputError("--photo", "file not found", where)
    if height not in ("absolute", "relative"):
        raise BadInputError("height", f"must be 'absolute' or 'relative', got {height!r}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with Image.open(path) as image:
                exif = image.getexif()
                gps = dict(exif.get_ifd(_GPS_IFD))
                tags = dict(exif.get_ifd(_EXIF_IFD))
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError, Image.DecompressionBombError) as error:
        raise BadInputError("--photo", f"not a readable image ({error})", where) from None
    xmp = read_xmp(path.read_bytes(), where)
    lat, lon = _latitude_longitude(gps, xmp, where)
    alt = _height_m(gps, xmp, height, takeoff_alt_m, where)
    missing = [f"drone-dji:Gimbal{axis}Degree" for axis in ("Roll", "Pitch", "Yaw") if f"Gimbal{axis}Degree" not in xmp]
    if missing:
        raise BadInputError("--photo", f"no gimbal attitude in the photo's XMP ({missing[0]} missing)", where)
    attitude = tuple(_xmp_number(xmp, f"Gimbal{axis}Degree", where) for axis in ("Roll", "Pitch", "Yaw"))
    try:
        return Pose(path.name, _time_s(tags, where), lat, lon, alt, attitude, "camera")
    except BadInputError as error:
        raise BadInputError(error.field, error.problem, where) from None


def read_photo_poses(paths, height: str = "absolute", takeoff_alt_m: float = 0.0) -> PoseTable:
    """The pose table of many photos, in the order given."""
    return PoseTable(tuple(read_photo_pose(p, height, takeoff_alt_m) for p in paths), "photos")


def _xmp_number(xmp: dict, key: str, where: str) -> float:
    try:
        value = float(xmp[key])
    except ValueError:
        raise BadInputError(f"drone-dji:{key}", f"{xmp[key]!r} is not a number", where) from None
    if not math.isfinite(value):
        raise BadInputError(f"drone-dji:{key}", f"must be finite, got {xmp[key]!r}", where)
    return value


def _rational(value) -> float:
    return float(value[0]) / float(value[1]) if isinstance(value, tuple) and len(value) == 2 else float(value)


def _degrees(value, reference, negative: str, tag: str, where: str) -> float:
    try:
        d, m, s = (_rational(v) for v in value)
    except (TypeError, ValueError, ZeroDivisionError):
        raise BadInputError(tag, f"not degrees, minutes, seconds: {value!r}", where) from None
    sign = -1.0 if str(reference).strip().upper().startswith(negative) else 1.0
    return sign * (d + m / 60.0 + s / 3600.0)


def _latitude_longitude(gps: dict, xmp: dict, where: str) -> tuple[float, float]:
    if 2 in gps and 4 in gps:
        return (_degrees(gps[2], gps.get(1, "N"), "S", "GPSLatitude", where),
                _degrees(gps[4], gps.get(3, "E"), "W", "GPSLongitude", where))
    longitude = "GpsLongitude" if "GpsLongitude" in xmp else "GpsLongtitude"  # DJI's own spelling
    if "GpsLatitude" in xmp and longitude in xmp:
        return _xmp_number(xmp, "GpsLatitude", where), _xmp_number(xmp, longitude, where)
    raise BadInputError("--photo", "no GPS position in the photo (EXIF GPSLatitude/GPSLongitude)", where)


def _height_m(gps: dict, xmp: dict, height: str, takeoff_alt_m: float, where: str) -> float:
    if height == "relative":
        if "RelativeAltitude" not in xmp:
            raise BadInputError("--photo", "no drone-dji:RelativeAltitude in the photo's XMP", where)
        return _xmp_number(xmp, "RelativeAltitude", where) + float(takeoff_alt_m)
    if "AbsoluteAltitude" in xmp:
        return _xmp_number(xmp, "AbsoluteAltitude", where)
    if 6 in gps:
        reference = gps.get(5, 0)
        below = (reference[0] if isinstance(reference, bytes) and reference else reference) == 1
        return -_rational(gps[6]) if below else _rational(gps[6])
    raise BadInputError("--photo", "no height in the photo (drone-dji:AbsoluteAltitude or EXIF GPSAltitude)", where)


def _time_s(tags: dict, where: str) -> float | None:
    text = tags.get(_DATETIME_ORIGINAL)
    if not text:
        return None
    try:
        moment = datetime.strptime(str(text).strip("\x00 "), "%Y:%m:%d %H:%M:%S")
    except ValueError:
        raise BadInputError("DateTimeOriginal", f"not 'YYYY:MM:DD HH:MM:SS': {text!r}", where) from None
    offset = str(tags.get(_OFFSET_ORIGINAL, "")).strip("\x00 ")
    zone = timezone.utc
    if re.fullmatch(r"[+-]\d\d:\d\d", offset):
        sign = -1 if offset[0] == "-" else 1
        zone = timezone(sign * timedelta(hours=int(offset[1:3]), minutes=int(offset[4:6])))
    seconds = moment.replace(tzinfo=zone).timestamp()
    subsec = str(tags.get(_SUBSEC_ORIGINAL, "")).strip("\x00 ")
    if subsec.isdigit():
        seconds += float("0." + subsec)
    return seconds
