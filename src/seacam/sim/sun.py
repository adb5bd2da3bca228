"""Where the sun is: NOAA's general solar position formulas (Spencer's Fourier series for
the declination and the equation of time), accurate to about 0.2 deg, enough to place a
glint."""

from __future__ import annotations

import math
from datetime import datetime, timezone

import numpy as np

from seacam.validate import in_range

__all__ = ["sun_position_deg", "sun_direction_ned"]


def sun_position_deg(when: datetime, lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """(elevation_deg, azimuth_deg clockwise from north) of the sun's centre, no refraction.

    ``when`` is a timezone-aware datetime (naive ones are taken as UTC).
    """
    lat = math.radians(in_range("lat_deg", lat_deg, -90.0, 90.0))
    in_range("lon_deg", lon_deg, -180.0, 360.0)
    if when.tzinfo is None:
        when = when.replace(tzinfo=timezone.utc)
    utc = when.astimezone(timezone.utc)
    start = datetime(utc.year, 1, 1, tzinfo=timezone.utc)
    days_in_year = 366 if (utc.year % 4 == 0 and (utc.year % 100 != 0 or utc.year % 400 == 0)) else 365
    hours = utc.hour + utc.minute / 60.0 + utc.second / 3600.0
    gamma = 2.0 * math.pi / days_in_year * ((utc - start).days + (hours - 12.0) / 24.0)
    eqtime_min = 229.18 * (0.000075 + 0.001868 * math.cos(gamma) - 0.032077 * math.sin(gamma)
                           - 0.014615 * math.cos(2 * gamma) - 0.040849 * math.sin(2 * gamma))
    decl = (0.006918 - 0.399912 * math.cos(gamma) + 0.070257 * math.sin(gamma) - 0.006758 * math.cos(2 * gamma)
            + 0.000907 * math.sin(2 * gamma) - 0.002697 * math.cos(3 * gamma) + 0.00148 * math.sin(3 * gamma))
    true_solar_min = hours * 60.0 + eqtime_min + 4.0 * lon_deg
    hour_angle = math.radians(true_solar_min / 4.0 - 180.0)
    cos_zenith = math.sin(lat) * math.sin(decl) + math.cos(lat) * math.cos(decl) * math.cos(hour_angle)
    zenith = math.acos(max(-1.0, min(1.0, cos_zenith)))
    # azimuth clockwise from north
    azimuth = math.atan2(math.sin(hour_angle),
                         math.cos(hour_angle) * math.sin(lat) - math.tan(decl) * math.cos(lat)) + math.pi
    return 90.0 - math.degrees(zenith), math.degrees(azimuth) % 360.0


def sun_direction_ned(elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    """Unit vector (3,) from the sea towards the sun, NED."""
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), -math.sin(e)])
