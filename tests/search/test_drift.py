"""A drifting target (IAMSAR leeway): the drift, the drifting frame, the moving map."""


import numpy as np
import pytest

from seacam.errors import BadInputError
from seacam.search.area import poc_eq_a19
from seacam.search.cost import plan_states
from seacam.search.area import SearchGrid
from seacam.search.drift import (PIW_1, DriftParticles, drift_frame_wind, drift_velocity_ne, leeway_modes,
                                 leeway_ne, leeway_particles, shift_course)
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


# ------------------------------------------------------------------ the spreading cloud
CELL_M = 50.0


def centred_grid(cells=120, sigma_m=100.0):
    """A grid of ``cells`` x ``cells`` cells of 50 m holding a normal POC of ``sigma_m``
    around the datum at its centre."""
    centres = (np.arange(cells) - cells / 2 + 0.5) * CELL_M
    north, east = np.meshgrid(centres, centres, indexing="ij")
    return SearchGrid(np.exp(-(north**2 + east**2) / (2 * sigma_m**2)), CELL_M, (-cells * CELL_M / 2,) * 2)


def moments(cloud, t):
    """Weighted centroid (2,) and variance (2,) of the particles at ``t``."""
    points, w = cloud.positions(t), cloud.weights
    centroid = w @ points
    return centroid, w @ (points - centroid) ** 2


def test_piw_leeway_halves_drift_right_and_left_of_downwind_with_opendrifts_scatter():
    """OBJECTPROP.DAT's PIW-1 (0.96 % downwind, +-0.54 % crosswind, 12.0 and 9.4 cm/s)
    in a 20 m/s wind from the west: downwind 0.192 m/s east, 0.108 m/s south (right) or
    north (left); OpenDrift's scatter std x (20/20 + 1/2) = 0.18 and 0.141 m/s."""
    (w_right, right, cov_right), (w_left, left, cov_left) = leeway_modes(Wind.from_direction(20.0, 270.0), PIW_1)
    assert w_right == w_left == 0.5
    np.testing.assert_allclose(right, [-0.108, 0.192], atol=1e-12)
    np.testing.assert_allclose(left, [0.108, 0.192], atol=1e-12)
    np.testing.assert_allclose(cov_right, [[0.141**2, 0.0], [0.0, 0.18**2]], atol=1e-12)
    np.testing.assert_allclose(cov_left, cov_right)


def test_the_cloud_keeps_its_mass_and_its_centroid_moves_with_leeway_and_current():
    """Earth frame: the centroid moves by (current + 0.96 % of the wind) x t and the map
    holds all the mass; in the drifting frame the centroid stays where it started."""
    grid = centred_grid()
    wind = Wind.from_direction(10.0, 180.0)  # blows north: leeway 0.096 m/s north
    current = np.array([0.0, 0.3])
    times = [0.0, 600.0, 1200.0, 1800.0]
    earth = leeway_particles(grid, times, wind, PIW_1, current, diffusivity_m2ps=2.0, count=4000, seed=1)
    moving = leeway_particles(grid, times, wind, PIW_1, current, 2.0, frame_drift_ne=current + [0.096, 0.0],
                              count=4000, seed=1)
    start, _ = moments(earth, 0.0)
    np.testing.assert_allclose(earth.poc_map(grid, 0.0), grid.rewards, atol=1.0 / 2000)  # drawn from the map
    for t in times:
        assert earth.poc_map(grid, t).sum() == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(moments(earth, t)[0] - start, (current + [0.096, 0.0]) * t, atol=1e-6)
        np.testing.assert_allclose(moments(moving, t)[0], start, atol=1e-6)


def test_diffusion_spreads_the_cloud_as_sqrt_t():
    """A passive tracer (no leeway, no current) with K = 5 m^2/s: the variance grows by
    2 K t on each axis, so the spread added grows as sqrt(t)."""
    grid = centred_grid()
    times = np.array([0.0, 600.0, 2400.0])
    cloud = leeway_particles(grid, times, Wind(8.0, 1.0), None, diffusivity_m2ps=5.0, count=200_000, seed=2)
    start = moments(cloud, 0.0)[1]
    grown = np.array([moments(cloud, t)[1] - start for t in times[1:]])
    np.testing.assert_allclose(grown, 2 * 5.0 * times[1:, None] * np.ones((1, 2)), rtol=0.03)
    np.testing.assert_allclose(np.sqrt(grown[1] / grown[0]), 2.0, rtol=0.03)  # 4x the time, 2x the spread


def test_leeway_scatter_spreads_the_cloud_linearly_in_time_and_splits_it():
    """No diffusion, a wind blowing east: downwind the variance grows by (0.12 t)^2,
    crosswind by (0.094 t)^2 + (0.054 t)^2 (the right and left halves 2 x 0.054 t apart)."""
    grid = centred_grid()
    t = 1000.0
    cloud = leeway_particles(grid, [0.0, t], Wind.from_direction(10.0, 270.0), PIW_1, count=200_000, seed=3)
    start = moments(cloud, 0.0)[1]
    grown = moments(cloud, t)[1] - start
    np.testing.assert_allclose(grown, [(0.094 * t) ** 2 + (0.054 * t) ** 2, (0.12 * t) ** 2], rtol=0.03)


def test_a_found_particle_is_off_the_map_and_counted_once():
    """A UAV over the datum with R_e = 200 m covers the 50 m cells whose four corners are
    within 200 m: the 6 x 6 cells around it less its 4 corner cells (a corner at 150,
    150 m is 212 m out); the particles in those 32 cells are found, once."""
    grid = centred_grid(20)
    cloud = leeway_particles(grid, [0.0, 60.0], Wind(), None, count=2000)
    search = cloud.start()
    found = search.find([[0.0, 0.0]], 200.0, 0.0, grid)
    cell = np.floor(cloud.positions(0.0) / CELL_M)  # -3..2 are the six rows/columns around the datum
    block = np.all((cell >= -3) & (cell <= 2), axis=1)
    corner = np.all((cell == -3) | (cell == 2), axis=1)
    assert found == pytest.approx(cloud.weights[block & ~corner].sum(), abs=1e-12) and found > 0.3
    assert search.find([[0.0, 0.0]], 200.0, 0.0, grid) == 0.0
    assert search.poc_map(grid, 0.0).sum() == pytest.approx(1.0 - found, abs=1e-12)


# ------------------------------------------------------------------ OpenDrift's particles
DATUM = (63.4, 10.2)
EPOCH_S = 1.7e9  # times in seconds since 1970-01-01, as OpenDrift writes them
FILL = 9.969209968386869e36  # netCDF's default fill of a float


def particle_layout():
    """Five particles over three steps 600 s apart (lat, lon (5, 3)), the cells (row,
    col) of a 10 x 10 grid of 100 m around DATUM each is in, and status: particle 3 is
    seeded at the second step (fill before), particle 4 is never placed (fill)."""
    from seacam.geometry import LocalFrame

    frame = LocalFrame(*DATUM)
    cells = np.array([[(5, 5), (5, 6), (5, 7)], [(2, 3), (2, 3), (2, 3)], [(5, 5), (6, 5), (7, 5)],
                      [(0, 0), (9, 9), (9, 9)], [(0, 0), (0, 0), (0, 0)]])
    ne = (cells - 5 + 0.5) * 100.0  # cell centres; the grid's south-west corner is 500 m south-west
    lat, lon, _ = frame.ned_to_geodetic(np.concatenate([ne, np.zeros((5, 3, 1))], axis=-1))
    status = np.zeros((5, 3), np.int32)
    status[3, 0] = -2147483647
    status[4, :] = -2147483647
    lat[3, 0] = lon[3, 0] = FILL
    lat[4, :] = lon[4, :] = FILL
    return lat, lon, status, cells


def write_netcdf3(path, lat, lon, status, times_s):
    from scipy.io import netcdf_file

    with netcdf_file(str(path), "w") as data:
        data.createDimension("trajectory", lat.shape[0])
        data.createDimension("time", lat.shape[1])
        time = data.createVariable("time", "f8", ("time",))
        time.units = "seconds since 1970-01-01 00:00:00"
        time[:] = EPOCH_S + np.asarray(times_s)
        for name, values, kind in (("lat", lat, "f4"), ("lon", lon, "f4"), ("status", status, "i4")):
            variable = data.createVariable(name, kind, ("trajectory", "time"))
            variable[:] = values
        data.variables["status"]._FillValue = np.int32(-2147483647)
        data.featureType = "trajectory"


def write_netcdf4(path, lat, lon, status, times_s):
    h5py = pytest.importorskip("h5py")
    with h5py.File(path, "w") as data:
        time = data.create_dataset("time", data=EPOCH_S + np.asarray(times_s))
        time.attrs["units"] = np.bytes_(b"seconds since 1970-01-01 00:00:00")
        for name, values in (("lat", lat.astype(np.float32)), ("lon", lon.astype(np.float32)), ("status", status)):
            data.create_dataset(name, data=values)
        data["lat"].attrs["_FillValue"] = np.float32(FILL)


@pytest.mark.parametrize("writer", [write_netcdf3, write_netcdf4], ids=["netcdf3", "netcdf4"])
def test_an_opendrift_file_gives_its_particles_binned_on_the_grid(tmp_path, writer):
    """Four particles are ever placed (each 1/4): at each step the map holds 1/4 in the
    cell of each particle in the water then; between steps they move in straight lines."""
    from seacam.geometry import LocalFrame
    from seacam.search.drift import opendrift_particles, read_trajectories

    lat, lon, status, cells = particle_layout()
    path = tmp_path / "leeway.nc"
    writer(path, lat, lon, status, [0.0, 600.0, 1200.0])
    trajectories = read_trajectories(path)
    np.testing.assert_allclose(trajectories.times_s, [0.0, 600.0, 1200.0])
    grid = SearchGrid(np.ones((10, 10)), 100.0, (-500.0, -500.0))
    cloud = opendrift_particles(trajectories, LocalFrame(*DATUM))
    for k, present in enumerate([(0, 1, 2), (0, 1, 2, 3), (0, 1, 2, 3)]):  # the particles in the water
        expected = np.zeros((10, 10))
        for p in present:
            expected[tuple(cells[p, k])] += 0.25
        np.testing.assert_allclose(cloud.poc_map(grid, 600.0 * k), expected, atol=1e-12)
    halfway = cloud.positions(300.0)
    np.testing.assert_allclose(halfway[0], [50.0, 100.0], atol=1.0)  # (5, 5) to (5, 6); float32 degrees: ~1 m
    assert np.isnan(halfway[3]).all()  # seeded at 600 s
    later = opendrift_particles(trajectories, LocalFrame(*DATUM), offset_s=600.0)
    np.testing.assert_allclose(later.poc_map(grid, 0.0), cloud.poc_map(grid, 600.0))  # launch 10 min into the run


def test_a_cloud_drifting_east_is_flown_in_its_own_frame(tmp_path):
    """Particles moving 0.5 m/s east: the frame's drift is that (closed form), and in that
    frame the particles stand still."""
    from seacam.geometry import LocalFrame
    from seacam.search.scenario import opendrift_datum, opendrift_drift

    frame = LocalFrame(*DATUM)
    rng = np.random.default_rng(5)
    start = rng.normal(0.0, 300.0, (400, 2))
    times = np.arange(0.0, 3601.0, 600.0)
    ne = start[:, None, :] + np.array([0.0, 0.5])[None, None, :] * times[None, :, None]
    lat, lon, _ = frame.ned_to_geodetic(np.concatenate([ne, np.zeros((*ne.shape[:2], 1))], axis=-1))
    path = tmp_path / "leeway.nc"
    write_netcdf3(path, lat, lon, np.zeros(lat.shape, np.int32), times)
    datum = opendrift_datum(path, 0.0)
    np.testing.assert_allclose(frame.geodetic_to_ned(*datum, 0.0)[:2], start.mean(axis=0), atol=0.5)
    grid, drift = opendrift_drift(path, datum, 3000.0, 100.0, 0.0, 3600.0)
    np.testing.assert_allclose(drift.drift_ne, [0.0, 0.5], atol=2e-3)
    still = drift.particles.positions(3600.0) - drift.particles.positions(0.0)
    assert np.abs(still).max() < 2.0
    assert grid.rewards.sum() == pytest.approx(1.0)


@pytest.mark.parametrize("content, problem", [(b"not a netcdf", "not a netCDF"), (b"CDF\x01garbage", "readable")])
def test_a_file_that_is_not_netcdf_is_refused_naming_the_option(tmp_path, content, problem):
    from seacam.search.drift import read_trajectories

    path = tmp_path / "x.nc"
    path.write_bytes(content)
    with pytest.raises(BadInputError, match=problem) as error:
        read_trajectories(path)
    assert error.value.field == "--drift-netcdf"


def test_the_pos_finds_the_moving_target_where_it_is_and_only_once():
    """A UAV flies east along a row: one particle (0.5) stays at its middle; the other
    (0.5) jumps at t = 100 s between 750 m west (passed at ~30 s) and 550 m east (reached
    at ~110 s). Jumping ahead of the UAV after being found it is not found again (POS
    1, not 1.5); jumping behind before it is reached it is missed (POS 0.5)."""
    from seacam.search.mission import fly_waypoints
    from seacam.search.vehicle import VehicleLimits

    grid = SearchGrid(np.ones((3, 20)), 100.0, (-150.0, -1000.0))

    def fly(east_before, east_after):
        positions = np.zeros((2, 3, 2))
        positions[1, :, 1] = [east_before, east_before, east_after]
        target = DriftParticles([0.0, 100.0, 100.01], positions, [0.5, 0.5])
        result = fly_waypoints(grid, np.array([[0.0, 3000.0]]), 16.0, Wind(), VehicleLimits(),
                               np.array([0.0, -1400.0, np.pi / 2]), 200.0, 3.0, drift_target=target)
        return result.pos[-1]

    assert fly(-750.0, 550.0) == pytest.approx(1.0, abs=1e-12)
    assert fly(550.0, -750.0) == pytest.approx(0.5, abs=1e-12)
    assert fly(550.0, 550.0) == pytest.approx(1.0, abs=1e-12)


def test_the_mpc_goes_where_the_moving_target_goes():
    """The cloud jumps 1.5 km east a minute after launch: the MPC UAV, reading the map of
    the unfound particles at each plan step, spends the mission east of where it would
    over the cloud that stays."""
    from seacam.search.mission import MissionConfig, PlannerConfig, simulate_mission

    grid = poc_eq_a19((30, 30), 100.0)
    still = leeway_particles(grid, [0.0], Wind(), None, count=3000)
    positions = np.repeat(still.positions_ne, 3, axis=1)
    positions[:, 2, 1] += 1500.0
    jump = DriftParticles([0.0, 60.0, 61.0], positions, still.weights)
    planner = PlannerConfig(sensor_radius_m=200.0, pso=PSOConfig(particles=32, iterations=4))

    def mean_east(target):
        config = MissionConfig(n_uavs=1, minutes=4.0, wind=Wind(), target=target)
        result = simulate_mission(grid, config, planner, np.random.default_rng(2))
        late = result.times_s > result.t_first_s + 60.0
        return result.tracks[0, late, 1].mean()

    assert mean_east(jump) > mean_east(still) + 300.0


# ------------------------------------------------------------------ the command line
def drifting_cloud_file(tmp_path):
    """An OpenDrift-like run: 600 particles around DATUM drifting 0.4 m/s north for 1 h."""
    from seacam.geometry import LocalFrame

    rng = np.random.default_rng(8)
    start = rng.normal(0.0, 400.0, (600, 2))
    times = np.arange(0.0, 3601.0, 300.0)
    ne = start[:, None, :] + np.array([0.4, 0.0])[None, None, :] * times[None, :, None]
    lat, lon, _ = LocalFrame(*DATUM).ned_to_geodetic(np.concatenate([ne, np.zeros((*ne.shape[:2], 1))], axis=-1))
    path = tmp_path / "run.nc"
    write_netcdf3(path, lat, lon, np.zeros(lat.shape, np.int32), times)
    return path


def test_simulate_searches_the_particles_of_an_opendrift_run(tmp_path, capsys):
    import json

    from seacam.cli.main import main

    path = drifting_cloud_file(tmp_path)
    args = ["search", "simulate", "--uavs", "1", "--duration-min", "0.5", "--speed-mps", "16",
            "--search-endurance-min", "6", "--particles", "16", "--iterations", "3", "--drift-netcdf", str(path)]
    assert main([*args, "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["drift"].startswith("OpenDrift particles")
    assert report["datum_from"].startswith("the --drift-netcdf particles")
    np.testing.assert_allclose(report["datum_deg"], DATUM, atol=2e-4)  # their centre at launch (~20 m)
    np.testing.assert_allclose(report["drift_ne_mps"], [0.4, 0.0], atol=2e-3)
    assert 0.0 < report["pos_at_0.5min"] <= 1.0


@pytest.mark.parametrize("extra, flag, text", [(["--target", "piw"], "--drift-netcdf", "without --target"),
                                               (["--drift-offset-min", "600"], "--drift-offset-min", "within"),
                                               ([], "--drift-netcdf", "not a netCDF")])
def test_simulate_refuses_a_drift_file_that_is_none_or_what_contradicts_it(tmp_path, capsys, extra, flag, text):
    from seacam.cli.main import main

    path = drifting_cloud_file(tmp_path)
    if not extra:
        path.write_text("lon,lat\n1,2\n")
    assert main(["search", "simulate", "--drift-netcdf", str(path), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and flag in err[0] and text in err[0]
