"""Coordinated-turn kinematics of a fixed-wing UAV in wind (thesis A.2.1, eqs. A.1-A.4).

State ``(north_m, east_m, course_rad)`` in the local NED plane; controls airspeed
``u_v`` (m/s) and roll ``u_phi`` (rad). The wind blows *towards* ``to_rad`` (the thesis's
"wind of 9.9 m/s pointing to 45 deg") at ``speed_mps``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seacam.errors import BadInputError
from seacam.search._kernels import GRAVITY, step_nb
from seacam.validate import finite, positive

__all__ = ["GRAVITY", "Wind", "VehicleLimits", "parse_wind", "step", "step_nb", "heading_rad",
           "ground_speed_mps"]



@dataclass(frozen=True)
class Wind:
    """Uniform wind: ``speed_mps`` blowing towards ``to_rad`` (clockwise from north)."""

    speed_mps: float = 0.0
    to_rad: float = 0.0

    def __post_init__(self):
        if finite("wind_speed_mps", self.speed_mps) < 0:
            raise BadInputError("wind_speed_mps", f"must be >= 0, got {self.speed_mps!r}")
        finite("wind_to_rad", self.to_rad)

    @classmethod
    def from_direction(cls, speed_mps: float, from_deg: float) -> "Wind":
        """The wind as weather reports give it: ``speed_mps`` from ``from_deg`` (clockwise
        from north, where it comes FROM); it blows towards ``from_deg + 180``."""
        finite("wind_from_deg", from_deg)
        return cls(speed_mps, math.radians((from_deg + 180.0) % 360.0))

    @property
    def from_deg(self) -> float:
        """Where the wind comes from, degrees clockwise from north in [0, 360)."""
        return (math.degrees(self.to_rad) + 180.0) % 360.0

    @property
    def velocity_ne(self) -> np.ndarray:
        return self.speed_mps * np.array([math.cos(self.to_rad), math.sin(self.to_rad)])


def parse_wind(text: str) -> Wind:
    """``"SPEED@TO_DEG"`` (m/s, degrees the wind blows towards) -> :class:`Wind`."""
    parts = str(text).split("@")
    if len(parts) != 2:
        raise BadInputError("wind", f"must be SPEED@TO_DEG like 9.9@45, got {text!r}")
    try:
        speed, to_deg = float(parts[0]), float(parts[1])
    except ValueError:
        raise BadInputError("wind", f"must be SPEED@TO_DEG like 9.9@45, got {text!r}") from None
    if not (math.isfinite(speed) and math.isfinite(to_deg)) or speed < 0:
        raise BadInputError("wind", f"speed must be >= 0 and finite, got {text!r}")
    return Wind(speed, math.radians(to_deg))


@dataclass(frozen=True)
class VehicleLimits:
    """Control bounds (A.7, A.8; A.7.4 values): airspeed in m/s, roll in degrees."""

    airspeed_min_mps: float = 12.0
    airspeed_max_mps: float = 22.0
    roll_max_deg: float = 45.0

    def __post_init__(self):
        low = positive("airspeed_min_mps", self.airspeed_min_mps)
        high = positive("airspeed_max_mps", self.airspeed_max_mps)
        if high < low:
            raise BadInputError("airspeed_max_mps", f"must be >= airspeed_min_mps ({low:g}), got {high:g}")
        roll = positive("roll_max_deg", self.roll_max_deg)
        if roll > 89.0:
            raise BadInputError("roll_max_deg", f"must be in (0, 89], got {roll:g}")

    @property
    def roll_max_rad(self) -> float:
        return math.radians(self.roll_max_deg)

    def check_wind(self, wind: Wind) -> None:
        """The model needs airspeed > wind speed (eq. A.3's arcsin)."""
        if wind.speed_mps >= self.airspeed_min_mps:
            raise BadInputError(
                "wind", f"speed {wind.speed_mps:g} m/s must be below the minimum airspeed "
                f"{self.airspeed_min_mps:g} m/s")


def heading_rad(course_rad, airspeed_mps, wind: Wind):
    """Aircraft heading psi from the course chi by the law of sines (eq. A.3)."""
    chi = np.asarray(course_rad, float)
    return chi - np.arcsin(wind.speed_mps / np.asarray(airspeed_mps, float) * np.sin(wind.to_rad - chi))


def ground_speed_mps(course_rad, airspeed_mps, wind: Wind):
    """Ground speed v_g (eq. A.2) for course ``course_rad`` and airspeed (arrays)."""
    chi = np.asarray(course_rad, float)
    u_v = np.asarray(airspeed_mps, float)
    psi = heading_rad(chi, u_v, wind)
    return np.hypot(u_v * np.cos(psi) + wind.speed_mps * np.cos(wind.to_rad),
                    u_v * np.sin(psi) + wind.speed_mps * np.sin(wind.to_rad))


def step(state, u_v, u_phi, wind: Wind, ts: float) -> np.ndarray:
    """Forward-Euler step of eqs. A.1-A.4 (numpy, broadcasting over leading axes).

    Parameters
    ----------
    state : (..., 3) north_m, east_m, course_rad
    u_v, u_phi : (...) airspeed (m/s) and roll (rad)
    wind : Wind
    ts : float, sampling period T_s (s)

    Returns
    -------
    (..., 3) next state.
    """
    state = np.asarray(state, float)
    chi = state[..., 2]
    u_v = np.asarray(u_v, float)
    psi = heading_rad(chi, u_v, wind)
    v_g = ground_speed_mps(chi, u_v, wind)
    rate = GRAVITY / v_g * np.tan(u_phi) * np.cos(chi - psi)
    return np.stack([state[..., 0] + ts * v_g * np.cos(chi),
                     state[..., 1] + ts * v_g * np.sin(chi),
                     chi + ts * rate], axis=-1)
