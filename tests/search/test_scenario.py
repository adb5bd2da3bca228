"""seacam.search.scenario: the operator's figures to an experiment, with bounded work."""

import math

import pytest

from seacam.errors import BadInputError
from seacam.geometry import load_camera
from seacam.search.scenario import (MAX_GRID_CELLS, Sweep, area_figures, area_grid, scenario, sweep,
                                    sweep_from_camera)
from seacam.search.vehicle import Wind


def test_the_thesis_area_from_its_figures():
    # A.7.2: V = 16 m/s, T = 60 min, W = 400 m -> Z = 23.04 km^2, a 4.8 km square, 48 x 48 cells
    figures = area_figures(16.0, 400.0)
    assert figures.effort_m2 == pytest.approx(23.04e6) and figures.side_m == pytest.approx(4800.0)
    assert figures.search_endurance_min == pytest.approx(60.0)
    assert area_grid(figures.side_m, 100.0).shape == (48, 48)
    # IAMSAR: 85% of an 80 min on-scene endurance is searched
    assert area_figures(16.0, 400.0, endurance_min=80.0).search_endurance_min == pytest.approx(68.0)
    assert area_figures(16.0, 400.0, facilities=3).total_effort_m2 == pytest.approx(3 * 23.04e6)


def test_a_nadir_camera_sweep_is_its_footprint():
    spec = load_camera("ir-640x480-7.5mm")
    result = sweep_from_camera(spec, 400.0)
    across, along = spec.intrinsics.nadir_footprint_m(400.0)
    assert result.width_m == across and result.sensor_radius_m == 0.5 * min(across, along)
    assert sweep(camera=spec, altitude_m=400.0) == result
    assert sweep() == Sweep(400.0, 200.0) and sweep(300.0, sensor_radius_m=250.0) == Sweep(300.0, 250.0)
    with pytest.raises(BadInputError, match="camera"):
        sweep(camera=spec)
    with pytest.raises(BadInputError, match="sweep_width_m"):
        sweep(400.0, camera=spec, altitude_m=400.0)


def test_a_grid_beyond_the_bound_is_refused_before_it_is_built():
    side = 4800.0
    cell = side / (math.isqrt(MAX_GRID_CELLS) + 1)
    with pytest.raises(BadInputError, match=r"cell_m: .* grid \(.*MiB a copy\)"):
        area_grid(side, cell)
    with pytest.raises(BadInputError, match="TiB"):
        area_grid(side, 1e-3)
    assert area_grid(side, side / math.isqrt(MAX_GRID_CELLS)).shape[0] == math.isqrt(MAX_GRID_CELLS)


def test_the_scenario_checks_sensor_and_wind():
    grid = area_grid(1000.0, 100.0)
    built = scenario(grid, Sweep(400.0, 200.0), Wind.from_direction(9.9, 225.0), n_uavs=2, minutes=5.0)
    assert built.mission.wind.to_rad == pytest.approx(math.radians(45.0))
    assert built.planner.sensor_radius_m == 200.0 and built.mission.n_uavs == 2
    with pytest.raises(BadInputError, match="sensor_radius_m"):
        scenario(grid, Sweep(100.0, 50.0), Wind())
    with pytest.raises(BadInputError, match="wind"):
        scenario(grid, Sweep(400.0, 200.0), Wind(13.0, 0.0))
    for minutes in (math.inf, math.nan, 601.0):
        with pytest.raises(BadInputError, match="minutes"):
            scenario(grid, Sweep(400.0, 200.0), Wind(), minutes=minutes)
    with pytest.raises(BadInputError, match="separation_m"):
        scenario(grid, Sweep(400.0, 200.0), Wind(), separation_m=math.nan)
