"""A drifting target: the POC map moves with the water and the wind (IAMSAR leeway).

A person in the water (PIW) drifts with the surface current plus a leeway downwind of
the 10 m wind. The leeway of "PIW-1, person in the water, unknown state (mean values)"
is 0.96 % of the wind speed downwind, no offset, crosswind zero on average (the
US Coast Guard / IAMSAR leeway taxonomy of Allen and Plourde, as tabulated in SAROPS
and in OpenDrift's Leeway model, object type 1).

A uniform drift translates the whole POC map rigidly, so the search is solved exactly in
the frame that drifts with it: there the cells stand still and a UAV's ground velocity is
its air velocity plus the wind minus the drift, i.e. it flies in the wind ``wind - drift``
(:func:`drift_frame_wind`). Tracks and plans go back to the earth frame by adding
``drift x t`` (:func:`to_earth`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from seacam.errors import BadInputError
from seacam.search.vehicle import Wind
from seacam.validate import finite

__all__ = ["PIW_DOWNWIND_SLOPE", "TARGETS", "leeway_ne", "drift_velocity_ne", "drift_frame_wind", "shift_course", "to_earth"]

#: Downwind leeway of a person in the water (PIW-1, mean values): 0.96 % of the wind speed.
PIW_DOWNWIND_SLOPE = 0.0096
#: What may be searched for: a target that stays put, or a person in the water.
TARGETS = ("fixed", "piw")


def leeway_ne(wind: Wind, target: str = "piw") -> np.ndarray:
    """(2,) north, east leeway velocity of ``target`` in ``wind`` (downwind), m/s."""
    if target == "fixed":
        return np.zeros(2)
    if target == "piw":
        return PIW_DOWNWIND_SLOPE * wind.velocity_ne
    raise BadInputError("target", f"must be one of {', '.join(TARGETS)}, got {target!r}")


def drift_velocity_ne(wind: Wind, current_speed_mps: float = 0.0, current_to_deg: float = 0.0,
                      target: str = "piw") -> np.ndarray:
    """(2,) north, east drift of the target, m/s: the current (``current_speed_mps``
    flowing towards ``current_to_deg``, clockwise from north) plus the leeway; a
    ``fixed`` target does not move."""
    speed = finite("current_speed_mps", current_speed_mps)
    if speed < 0:
        raise BadInputError("current_speed_mps", f"must be >= 0, got {current_speed_mps}")
    if target == "fixed":
        return leeway_ne(wind, target)
    to = math.radians(finite("current_to_deg", current_to_deg))
    return speed * np.array([math.cos(to), math.sin(to)]) + leeway_ne(wind, target)


def drift_frame_wind(wind: Wind, drift_ne) -> Wind:
    """The wind a UAV meets in the frame drifting at ``drift_ne`` (m/s): ``wind - drift``."""
    velocity = wind.velocity_ne - np.asarray(drift_ne, float)
    return Wind(float(np.hypot(*velocity)), float(math.atan2(velocity[1], velocity[0])))


def shift_course(course_rad, airspeed_mps, wind: Wind, offset_ne) -> np.ndarray:
    """The ground course of the same flight seen from a frame moving at ``-offset_ne``:
    the heading psi from the course chi in ``wind`` (A.3: sin(chi - psi) = w/V sin(psi_w
    - chi)), then the course of V a(psi) + wind + offset. Arrays broadcast; radians."""
    course = np.asarray(course_rad, float)
    airspeed = np.asarray(airspeed_mps, float)
    heading = course - np.arcsin(wind.speed_mps / airspeed * np.sin(wind.to_rad - course))
    north = airspeed * np.cos(heading) + wind.velocity_ne[0] + offset_ne[0]
    east = airspeed * np.sin(heading) + wind.velocity_ne[1] + offset_ne[1]
    return np.arctan2(east, north)


def to_earth(result, drift_ne, plan_step_s: float, frame_wind: Wind):
    """A MissionResult flown in the drifting frame (in ``frame_wind``), in the earth
    frame: every track sample and planned point moved by ``drift x t`` (a plan's points
    are ``plan_step_s`` apart from its start t0), every course turned to the course over
    ground; the POS, the visited cells and the times are the frame's own."""
    drift = np.asarray(drift_ne, float)
    tracks = result.tracks.copy()
    tracks[:, :, :2] += result.times_s[None, :, None] * drift
    tracks[:, :, 2] = shift_course(tracks[:, :, 2], tracks[:, :, 3], frame_wind, drift)
    plans = [(t0, uav, path + (t0 + plan_step_s * np.arange(len(path)))[:, None] * drift)
             for t0, uav, path in result.plans]
    return replace(result, tracks=tracks, plans=plans)
