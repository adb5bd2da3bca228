"""Geographic positions through pyproj: WGS84 <-> any CRS <-> a local north-east-down frame.

The local frame is the exact ellipsoidal tangent frame at an origin (lat, lon, height):
ECEF through pyproj, then the NED rotation. No home-made map projection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from pyproj import CRS, Geod, Transformer

from seacam.errors import BadInputError
from seacam.validate import finite, in_range

__all__ = ["GEOD", "LocalFrame", "utm_crs_for", "transformer", "geodetic_to_crs", "crs_to_geodetic"]

GEOD = Geod(ellps="WGS84")


@lru_cache(maxsize=64)
def transformer(src: str, dst: str) -> Transformer:
    """Cached always-xy pyproj Transformer between two CRS given as strings."""
    return Transformer.from_crs(CRS.from_user_input(src), CRS.from_user_input(dst), always_xy=True)


def utm_crs_for(lat_deg: float, lon_deg: float) -> CRS:
    """The WGS84 UTM zone CRS containing a point (Norway's exceptions included by pyproj)."""
    from pyproj.aoi import AreaOfInterest
    from pyproj.database import query_utm_crs_info

    infos = query_utm_crs_info(
        datum_name="WGS 84",
        area_of_interest=AreaOfInterest(lon_deg, lat_deg, lon_deg, lat_deg),
    )
    if not infos:
        raise BadInputError("lat_deg/lon_deg", f"no UTM zone for ({lat_deg}, {lon_deg})")
    # query returns candidate zones; take the one whose central meridian is nearest.
    def distance(info):
        zone = int(info.code[-2:])
        return abs(((lon_deg - (zone * 6 - 183)) + 180) % 360 - 180)

    return CRS.from_epsg(int(min(infos, key=distance).code))


def geodetic_to_crs(lat_deg, lon_deg, crs) -> tuple[np.ndarray, np.ndarray]:
    """WGS84 latitude/longitude -> (x, y) in ``crs``."""
    t = transformer("EPSG:4326", CRS.from_user_input(crs).to_string())
    x, y = t.transform(np.asarray(lon_deg, float), np.asarray(lat_deg, float))
    return np.asarray(x), np.asarray(y)


def crs_to_geodetic(x, y, crs) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) in ``crs`` -> WGS84 (lat_deg, lon_deg)."""
    t = transformer(CRS.from_user_input(crs).to_string(), "EPSG:4326")
    lon, lat = t.transform(np.asarray(x, float), np.asarray(y, float))
    return np.asarray(lat), np.asarray(lon)


def _longitude(name: str, value: float) -> float:
    """A longitude in [-180, 360) degrees (east of Greenwich, either convention)."""
    lon = finite(name, value)
    if not -180.0 <= lon < 360.0:
        raise BadInputError(name, f"must be in [-180, 360), got {value!r}")
    return lon


def _check_positions(lat: np.ndarray, lon: np.ndarray, height: np.ndarray) -> None:
    """Refuse arrays of WGS84 positions with a latitude, longitude or height out of range."""
    for name, values, low, high in (("lat_deg", lat, -90.0, 90.0), ("lon_deg", lon, -180.0, 360.0),
                                    ("alt_m", height, -1e7, 1e8)):
        with np.errstate(invalid="ignore"):
            bad = ~((values >= low) & ((values < high) if name == "lon_deg" else (values <= high)))
        if bad.any():
            value = values[bad].flat[0]
            bracket = ")" if name == "lon_deg" else "]"
            raise BadInputError(name, f"must be in [{low:g}, {high:g}{bracket}, got {value!r}")


@dataclass(frozen=True)
class LocalFrame:
    """North-east-down frame with its origin at (lat_deg, lon_deg, height_m) on WGS84.

    Heights are ellipsoidal; seacam treats them as heights above the sea (the geoid
    separation is constant over a camera's view and cancels in the geometry).
    """

    lat_deg: float
    lon_deg: float
    height_m: float = 0.0
    _origin_ecef: np.ndarray = field(init=False, repr=False, compare=False)
    _ned_from_ecef: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        lat = in_range("lat_deg", self.lat_deg, -90.0, 90.0)
        lon = _longitude("lon_deg", self.lon_deg)
        finite("height_m", self.height_m)
        to_ecef = transformer("EPSG:4979", "EPSG:4978")
        origin = np.array(to_ecef.transform(lon, lat, self.height_m))
        phi, lam = math.radians(lat), math.radians(lon)
        sp, cp, sl, cl = math.sin(phi), math.cos(phi), math.sin(lam), math.cos(lam)
        rotation = np.array(
            [[-sp * cl, -sp * sl, cp], [-sl, cl, 0.0], [-cp * cl, -cp * sl, -sp]]
        )
        object.__setattr__(self, "_origin_ecef", origin)
        object.__setattr__(self, "_ned_from_ecef", rotation)

    def geodetic_to_ned(self, lat_deg, lon_deg, height_m) -> np.ndarray:
        """WGS84 positions (arrays broadcast together) -> NED metres (..., 3)."""
        lat, lon, h = np.broadcast_arrays(
            np.asarray(lat_deg, float), np.asarray(lon_deg, float), np.asarray(height_m, float)
        )
        _check_positions(lat, lon, h)
        x, y, z = transformer("EPSG:4979", "EPSG:4978").transform(lon, lat, h)
        ecef = np.stack([x, y, z], axis=-1) - self._origin_ecef
        return ecef @ self._ned_from_ecef.T

    def ned_to_geodetic(self, points_ned) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """NED metres (..., 3) -> WGS84 (lat_deg, lon_deg, height_m)."""
        ned = np.asarray(points_ned, dtype=np.float64)
        ecef = ned @ self._ned_from_ecef + self._origin_ecef
        lon, lat, h = transformer("EPSG:4978", "EPSG:4979").transform(
            ecef[..., 0], ecef[..., 1], ecef[..., 2]
        )
        return np.asarray(lat), np.asarray(lon), np.asarray(h)

    def destination(self, azimuth_rad, ground_distance_m) -> tuple[np.ndarray, np.ndarray]:
        """(lat_deg, lon_deg) at a geodesic distance and azimuth from the origin."""
        azimuth_deg = np.degrees(np.asarray(azimuth_rad, float))
        distance = np.asarray(ground_distance_m, float)
        azimuth_deg, distance = np.broadcast_arrays(azimuth_deg, distance)
        lon, lat, _ = GEOD.fwd(
            np.full(distance.shape, self.lon_deg), np.full(distance.shape, self.lat_deg),
            azimuth_deg, distance,
        )
        return np.asarray(lat), np.asarray(lon)
