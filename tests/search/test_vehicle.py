"""Coordinated turn in wind (A.1-A.4) against closed forms."""

import math

import numpy as np
import pytest

from seacam.errors import BadInputError
from seacam.search.vehicle import (GRAVITY, VehicleLimits, Wind, ground_speed_mps, parse_wind,
                                   step, step_nb)

RTOL_RADIUS = 2e-3   # Euler at 10 ms over one turn
ATOL_DRIFT_M = 3.0   # over a 60 s loop at 10 ms steps
ATOL_MPS = 1e-9


def _fly(state, u_v, u_phi, wind, ts, n):
    out = [np.asarray(state, float)]
    for _ in range(n):
        out.append(step(out[-1], u_v, u_phi, wind, ts))
    return np.array(out)


@pytest.mark.parametrize("speed, roll_deg", [(16.0, 30.0), (12.0, 45.0), (22.0, 10.0)])
def test_turn_radius_without_wind(speed, roll_deg):
    phi = math.radians(roll_deg)
    expected = speed**2 / (GRAVITY * math.tan(phi))
    period = 2 * math.pi * expected / speed
    track = _fly([0, 0, 0.3], speed, phi, Wind(), 0.001, int(period / 0.001))
    centre = track[:, :2].mean(axis=0)
    radius = np.linalg.norm(track[:, :2] - centre, axis=1)
    assert radius.mean() == pytest.approx(expected, rel=RTOL_RADIUS)


def test_wind_drifts_a_loop_by_wind_times_period():
    speed, phi = 16.0, math.radians(30.0)
    wind = Wind(5.0, math.radians(45.0))
    period = 2 * math.pi * speed / (GRAVITY * math.tan(phi))  # one turn of the air heading
    ts = 0.001
    n = int(round(period / ts))
    track = _fly([0, 0, 0.0], speed, phi, wind, ts, n)
    drift = track[-1, :2] - track[0, :2]
    np.testing.assert_allclose(drift, wind.velocity_ne * n * ts, atol=ATOL_DRIFT_M)


def test_ground_speed_head_tail_and_crosswind():
    wind = Wind(9.9, math.radians(45.0))
    assert ground_speed_mps(math.radians(45.0), 16.0, wind) == pytest.approx(25.9, abs=ATOL_MPS)
    assert ground_speed_mps(math.radians(225.0), 16.0, wind) == pytest.approx(6.1, abs=ATOL_MPS)
    cross = ground_speed_mps(math.radians(135.0), 16.0, wind)
    assert cross == pytest.approx(math.sqrt(16.0**2 - 9.9**2), abs=1e-9)


def test_straight_flight_keeps_course_and_numba_matches_numpy():
    wind = Wind(9.9, math.radians(45.0))
    rng = np.random.default_rng(3)
    for _ in range(20):
        state = rng.uniform([-100, -100, -3], [100, 100, 3])
        u_v, u_phi = rng.uniform(12, 22), rng.uniform(-0.7, 0.7)
        a = step(state, u_v, u_phi, wind, 1.0)
        b = step_nb(*state, u_v, u_phi, wind.speed_mps, wind.to_rad, 1.0)[:3]
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)
    assert step([0, 0, 1.0], 16.0, 0.0, wind, 1.0)[2] == 1.0


def test_limits_and_wind_validation():
    with pytest.raises(BadInputError, match="roll_max_deg"):
        VehicleLimits(roll_max_deg=89.5)
    with pytest.raises(BadInputError, match="airspeed_min_mps"):
        VehicleLimits(airspeed_min_mps=0.0)
    with pytest.raises(BadInputError, match="airspeed_max_mps"):
        VehicleLimits(airspeed_min_mps=15.0, airspeed_max_mps=14.0)
    with pytest.raises(BadInputError, match="wind"):
        VehicleLimits().check_wind(Wind(12.5, 0.0))
    wind = parse_wind("9.9@45")
    assert wind.speed_mps == 9.9 and wind.to_rad == pytest.approx(math.pi / 4)
    for bad in ("9.9", "a@b", "-1@0", "9.9@45@3"):
        with pytest.raises(BadInputError, match="wind"):
            parse_wind(bad)


def test_wind_from_direction_is_the_opposite_of_where_it_blows():
    wind = Wind.from_direction(5.0, 225.0)
    assert wind.to_rad == pytest.approx(math.radians(45.0), abs=1e-15)
    assert wind.from_deg == pytest.approx(225.0)
    # a wind from the north (0 deg) pushes the aircraft south: negative north velocity
    assert Wind.from_direction(5.0, 0.0).velocity_ne == pytest.approx([-5.0, 0.0], abs=1e-12)
