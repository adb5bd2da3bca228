"""A drifting target (IAMSAR leeway): the drift, the drifting frame, the moving map."""


import numpy as np
import pytest

from seacam.errors import BadInputError
from seacam.search.area import poc_eq_a19
from seacam.search.cost import plan_states
from seacam.search.drift import drift_frame_wind, drift_velocity_ne, leeway_ne, shift_course
from seacam.search.experiment import run_mpc
from seacam.search.pso import PSOConfig
from seacam.search.scenario import Sweep, scenario
from seacam.search.vehicle import Wind


def test_person_in_the_water_drifts_with_the_current_and_0_96_percent_of_the_wind():
    wind = Wind.from_direction(10.0, 180.0)  # from the south: blows north
    np.testing.assert_allclose(leeway_ne(wind), [0.096, 0.0], atol=1e-12)
    np.testing.assert_allclose(drift_velocity_ne(wind, 0.5, 90.0), [0.096, 0.5], atol=1e-12)
    np.testing.assert_allclose(drift_velocity_ne(wind, 0.5, 90.0, "fixed"), [0.0, 0.0])
    with pytest.raises(BadInputError, match="current_speed_mps"):
        drift_velocity_ne(wind, -1.0)
    with pytest.raises(BadInputError, match="target"):
        leeway_ne(wind, "raft")


def test_flying_in_the_drifting_frame_is_flying_in_the_real_wind():
    """A flight integrated in the wind ``wind - drift`` from the course over the water,
    moved by ``drift x t``, is the flight integrated in the real wind (ground velocity =
    air velocity + wind): the same to the Euler steps' error, which shrinks with them.
    (At a constant airspeed: the model's state is the course over ground, which it holds
    through an airspeed step, so such a step differs by frame as the crab angle does.)"""
    wind, drift = Wind.from_direction(9.9, 225.0), np.array([0.3, -1.2])
    moving = drift_frame_wind(wind, drift)
    rng = np.random.default_rng(3)
    steps = np.column_stack([np.full(30, 18.0), rng.uniform(-0.6, 0.6, 30)])
    errors = []
    for per_s in (10, 100):
        controls, ts = np.repeat(steps, per_s, axis=0), 1.0 / per_s
        state = np.array([100.0, -50.0, 0.4])
        earth = plan_states(state, controls, ts, wind.speed_mps, wind.to_rad)
        over_water = state.copy()
        over_water[2] = shift_course(state[2], controls[0, 0], wind, -drift)
        framed = plan_states(over_water, controls, ts, moving.speed_mps, moving.to_rad)
        t = ts * np.arange(len(earth))[:, None]
        courses = shift_course(framed[1:, 2], controls[:, 0], moving, drift)
        errors.append((np.abs(framed[:, :2] + drift * t - earth[:, :2]).max(),
                       np.abs(np.angle(np.exp(1j * (courses - earth[1:, 2])))).max()))
    (far_m, far_rad), (near_m, near_rad) = errors
    assert near_m < 0.2 and near_rad < 1e-3
    assert near_m < far_m / 5  # first-order convergence


def test_the_planner_follows_the_moving_map():
    """With a 3 m/s current to the east, the searching UAV's track follows the drifting
    datum: in the frame of the moving map it stays over the area (within R_e of it)."""
    grid = poc_eq_a19((18, 18), 100.0)
    pso = PSOConfig(particles=32, iterations=4)
    minutes = 3.0

    def mean_east(drift_ne):
        case = scenario(grid, Sweep(400.0, 200.0), Wind(), 1, minutes, pso, drift_ne=drift_ne)
        result = run_mpc(case, 1, 1, seed=1)[0]
        late = result.times_s > result.t_first_s
        east = result.tracks[0, late, 1]
        return east.mean(), east - drift_ne[1] * result.times_s[late]

    fixed, _ = mean_east((0.0, 0.0))
    drifting, relative = mean_east((0.0, 3.0))
    assert drifting > fixed + 150.0  # the map moved ~ 3 m/s x 2 min east; the UAV went with it
    assert np.abs(relative).max() < grid.size_m[1] / 2 + 200.0
