"""A drifting target: where a person in the water may be over the mission, drifting
with the water and the wind (IAMSAR leeway) or as the particles of an OpenDrift Leeway run.

Leeway (Allen and Plourde 1999, "Review of leeway: field experiments and implementation",
US Coast Guard R&D Center report CG-D-08-99, the coefficients the IAMSAR Manual vol. II
and SAROPS use; tabulated in OpenDrift's ``OBJECTPROP.DAT``): an object drifts with the
surface current plus a leeway linear in the 10 m wind speed W, downwind ``slope x W +
offset`` and crosswind, right or left of downwind (half the objects each way), with the
regression's residual standard deviation. As in OpenDrift's Leeway model each object
keeps one draw of that residual, so its leeway scatters by ``std x (W / 20 m/s + 1/2)``
and the cloud's spread from it grows linearly with time; a horizontal diffusivity K
(m^2/s) adds a random walk whose spread grows as sqrt(2 K t).

Both kinds are :class:`DriftParticles`: weighted particles, positions at a few times,
straight lines in between. A mission is flown in the frame that drifts with their mean
drift (:func:`drift_frame_wind`): there a uniform drift leaves the cells still and a UAV
meets the wind ``wind - drift``; tracks and plans go back to the earth frame by adding
``drift x t`` (:func:`to_earth`). What still moves in that frame (the spread, the
right/left split, an OpenDrift cloud's own motion) is searched as a
:class:`TargetSearch`: a particle within the sensor radius of a UAV is found (POD = 1),
its weight is the probability collected, and the map the planner reads at each plan step
is the weight of the particles not found yet, binned on the search grid: the Bayesian
update of a search for a moving target, so POS never counts a probability twice.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from seacam.errors import BadInputError
from seacam.search.vehicle import Wind
from seacam.validate import finite

__all__ = ["PIW_DOWNWIND_SLOPE", "TARGETS", "Leeway", "PIW_1", "LEEWAY", "leeway_ne", "drift_velocity_ne",
           "leeway_modes", "DriftParticles", "TargetSearch", "leeway_particles", "Trajectories", "read_trajectories",
           "opendrift_particles", "mean_drift_ne", "drift_frame_wind", "shift_course", "to_earth", "MAX_PARTICLES",
           "MAX_PARTICLE_STEPS"]

#: What may be searched for: a target that stays put, or a person in the water.
TARGETS = ("fixed", "piw")
#: The most particles a drift holds, and particle positions (particles x times: 160 MB a copy).
MAX_PARTICLES = 1_000_000
MAX_PARTICLE_STEPS = 10_000_000


@dataclass(frozen=True)
class Leeway:
    """Leeway coefficients of one object class: ``downwind``, ``right`` and ``left`` (of
    downwind) are each (slope, a fraction of the 10 m wind speed W; offset, m/s; the
    residual's standard deviation, m/s): leeway = slope x W + offset (Allen and Plourde
    1999; OpenDrift's OBJECTPROP.DAT gives slopes in % and offsets and deviations in cm/s)."""

    name: str
    downwind: tuple[float, float, float]
    right: tuple[float, float, float]
    left: tuple[float, float, float]


#: "PIW-1, person in the water, unknown state (mean values)": 0.96 % downwind, +-0.54 %
#: crosswind, residual deviations 12.0 and 9.4 cm/s (OBJECTPROP.DAT, object 1).
PIW_1 = Leeway("PIW-1 person in the water, unknown state (mean values)",
               (0.0096, 0.0, 0.120), (0.0054, 0.0, 0.094), (-0.0054, 0.0, 0.094))
#: Downwind leeway of a person in the water (PIW-1, mean values): 0.96 % of the wind speed.
PIW_DOWNWIND_SLOPE = PIW_1.downwind[0]
#: The leeway of each drifting target.
LEEWAY = {"piw": PIW_1}


def _target_leeway(target: str) -> Leeway | None:
    if target == "fixed":
        return None
    if target in LEEWAY:
        return LEEWAY[target]
    raise BadInputError("target", f"must be one of {', '.join(TARGETS)}, got {target!r}")


def _axes(wind: Wind) -> tuple[np.ndarray, np.ndarray]:
    """(2,) north, east unit vectors downwind and right of downwind."""
    down = np.array([math.cos(wind.to_rad), math.sin(wind.to_rad)])
    return down, np.array([-down[1], down[0]])


def leeway_modes(wind: Wind, leeway: Leeway) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """The right and left drifting halves of ``leeway`` objects in ``wind``: (weight 0.5,
    mean leeway velocity (2,) north, east m/s, velocity covariance (2, 2) m^2/s^2)."""
    down, right = _axes(wind)
    speed = wind.speed_mps
    scatter = speed / 20.0 + 0.5  # OpenDrift Leeway: residual eps -> eps (W / 20 + 1/2)
    slope, offset, std = leeway.downwind
    along, along_sd = slope * speed + offset, std * scatter
    modes = []
    for cross_slope, cross_offset, cross_std in (leeway.right, leeway.left):
        mean = along * down + (cross_slope * speed + cross_offset) * right
        cov = along_sd**2 * np.outer(down, down) + (cross_std * scatter) ** 2 * np.outer(right, right)
        modes.append((0.5, mean, cov))
    return modes


def leeway_ne(wind: Wind, target: str = "piw") -> np.ndarray:
    """(2,) north, east mean leeway velocity of ``target`` in ``wind``, m/s (the
    average of its right and left drifting halves: downwind for a person in the water)."""
    leeway = _target_leeway(target)
    if leeway is None:
        return np.zeros(2)
    return sum(weight * mean for weight, mean, _ in leeway_modes(wind, leeway))


def _current_ne(current_speed_mps: float, current_to_deg: float) -> np.ndarray:
    speed = finite("current_speed_mps", current_speed_mps)
    if speed < 0:
        raise BadInputError("current_speed_mps", f"must be >= 0, got {current_speed_mps}")
    to = math.radians(finite("current_to_deg", current_to_deg))
    return speed * np.array([math.cos(to), math.sin(to)])


def drift_velocity_ne(wind: Wind, current_speed_mps: float = 0.0, current_to_deg: float = 0.0,
                      target: str = "piw") -> np.ndarray:
    """(2,) north, east mean drift of the target, m/s: the current (``current_speed_mps``
    flowing towards ``current_to_deg``, clockwise from north) plus the mean leeway; a
    ``fixed`` target does not move."""
    current = _current_ne(current_speed_mps, current_to_deg)
    if _target_leeway(target) is None:
        return np.zeros(2)
    return current + leeway_ne(wind, target)


# ------------------------------------------------------------------ the particles
@dataclass(frozen=True)
class DriftParticles:
    """Where a drifting target may be: P weighted particles at K times.

    ``times_s`` (K,) increasing, seconds after launch; ``positions_ne`` (P, K, 2) north,
    east metres from the datum in the frame the missions are flown in (NaN where a
    particle is not in the water then); ``weights`` (P,) the probability each stands for
    (sum 1). Between two times a particle moves in a straight line; before the first and
    after the last it is held.
    """

    times_s: np.ndarray
    positions_ne: np.ndarray
    weights: np.ndarray

    def __post_init__(self):
        times = np.asarray(self.times_s, float).ravel()
        positions = np.asarray(self.positions_ne, float)
        weights = np.asarray(self.weights, float).ravel()
        if positions.ndim != 3 or positions.shape[1:] != (times.size, 2) or weights.size != positions.shape[0]:
            raise BadInputError("drift_particles", f"need (P, {times.size}, 2) positions and P weights, got "
                                             f"{positions.shape} and {weights.size}")
        if times.size < 1 or not (np.all(np.isfinite(times)) and np.all(np.diff(times) > 0)):
            raise BadInputError("drift_particles", "times must be finite and increasing")
        if not (np.all(np.isfinite(weights)) and weights.min(initial=0.0) >= 0 and weights.sum() > 0):
            raise BadInputError("drift_particles", "weights must be finite, >= 0 and not all zero")
        object.__setattr__(self, "times_s", times)
        object.__setattr__(self, "positions_ne", np.ascontiguousarray(positions))
        object.__setattr__(self, "weights", weights / weights.sum())
        # (K, P, 2): one time's positions side by side, read at every simulation step
        object.__setattr__(self, "_by_time", np.ascontiguousarray(positions.transpose(1, 0, 2)))

    def positions(self, t_s: float) -> np.ndarray:
        """(P, 2) north, east of every particle at ``t_s`` (NaN: not in the water)."""
        times, by_time = self.times_s, self._by_time
        if t_s <= times[0]:
            return by_time[0]
        if t_s >= times[-1]:
            return by_time[-1]
        k = int(np.searchsorted(times, t_s, side="right")) - 1
        a = (t_s - times[k]) / (times[k + 1] - times[k])
        return by_time[k] + a * (by_time[k + 1] - by_time[k])

    def poc_map(self, grid, t_s: float, unfound: np.ndarray | None = None) -> np.ndarray:
        """(M, N) probability that the target is in each cell of ``grid`` at ``t_s`` (and,
        with the ``unfound`` (P,) mask, not found yet): the particles' weights binned."""
        points = self.positions(t_s)
        keep = np.isfinite(points[:, 0]) if unfound is None else np.isfinite(points[:, 0]) & unfound
        rows = np.floor((points[keep, 0] - grid.origin_ne[0]) / grid.cell_m).astype(np.int64)
        cols = np.floor((points[keep, 1] - grid.origin_ne[1]) / grid.cell_m).astype(np.int64)
        m, n = grid.shape
        inside = (rows >= 0) & (rows < m) & (cols >= 0) & (cols < n)
        flat = np.bincount(rows[inside] * n + cols[inside], self.weights[keep][inside], minlength=m * n)
        return flat.reshape(m, n)

    def start(self) -> "TargetSearch":
        """A new search for the target: nothing found yet."""
        return TargetSearch(self)


class TargetSearch:
    """One mission's search for a drifting target (POD = 1): a particle is found when the
    cell it is in is covered by a UAV (the four corners within the sensor radius, the
    rule the grid's cells are collected by, A.16), its weight is the probability
    collected, and it leaves the map the planner reads (the search's Bayesian update:
    the map is the target's probability given that it has not been found)."""

    def __init__(self, particles: DriftParticles):
        self.particles = particles
        self.unfound = np.ones(particles.weights.size, dtype=bool)

    def poc_map(self, grid, t_s: float) -> np.ndarray:
        """(M, N) probability that the target is in each cell at ``t_s`` and not found yet."""
        return self.particles.poc_map(grid, t_s, self.unfound)

    def find(self, points_ne, radius_m: float, t_s: float, grid) -> float:
        """The probability found at ``t_s`` by sensors at ``points_ne`` (U, 2), metres,
        over the cells of ``grid`` (and their continuation beyond it)."""
        here = self.particles.positions(t_s)
        north, east = here[:, 0], here[:, 1]
        origin, cell = np.asarray(grid.origin_ne, float), grid.cell_m
        reach = radius_m + cell
        found = []
        for point in np.asarray(points_ne, float).reshape(-1, 2):
            with np.errstate(invalid="ignore"):  # NaN (not in the water) is never near
                near = np.flatnonzero((np.abs(north - point[0]) <= reach) & (np.abs(east - point[1]) <= reach)
                                      & self.unfound)
            centres = origin + (np.floor((here[near] - origin) / cell) + 0.5) * cell
            far = np.abs(centres - point) + 0.5 * cell  # the farthest corner of each particle's cell
            found.append(near[far[:, 0] ** 2 + far[:, 1] ** 2 <= radius_m**2])
        hit = np.unique(np.concatenate(found)) if found else np.zeros(0, np.int64)
        self.unfound[hit] = False
        return float(self.particles.weights[hit].sum())


def _check_size(particles: int, steps: int, field: str) -> None:
    if particles * steps > MAX_PARTICLE_STEPS:
        raise BadInputError(field, f"{particles:,} particles at {steps} times are too many "
                                   f"({particles * steps:,} positions, at most {MAX_PARTICLE_STEPS:,})")


def leeway_particles(grid, times_s, wind: Wind, leeway: Leeway | None = PIW_1, current_ne=(0.0, 0.0),
                     diffusivity_m2ps: float = 0.0, frame_drift_ne=(0.0, 0.0), count: int = 20_000,
                     seed: int = 0) -> DriftParticles:
    """``count`` particles drawn from the launch POC ``grid.rewards`` and drifted over
    ``times_s`` (s after launch) as the module docstring says: the current ``current_ne``
    (m/s), the ``leeway`` in ``wind`` (None: no leeway, a passive tracer; half the
    particles right of downwind, half left) with each particle's own scatter, and a
    random walk of diffusivity K (m^2/s). Positions are in the frame moving at
    ``frame_drift_ne`` (m/s; the mean drift, or zero for the earth frame).

    Each cell gets particles in proportion to its POC, in pairs that start together and
    drift apart by opposite draws (right and left, +-scatter, +-walk), so the cloud's
    mean moves exactly with the mean drift and holds the launch map's mass."""
    times = np.asarray(times_s, float).ravel()
    diffusivity = finite("diffusivity_m2ps", diffusivity_m2ps)
    if diffusivity < 0:
        raise BadInputError("diffusivity_m2ps", f"must be >= 0, got {diffusivity_m2ps}")
    if not 2 <= int(count) <= MAX_PARTICLES:
        raise BadInputError("drift_particles", f"must be 2 to {MAX_PARTICLES:,}, got {count}")
    _check_size(int(count), times.size, "drift_particles")
    rng = np.random.default_rng(int(seed))
    poc = grid.rewards.ravel()
    pairs = int(count) // 2
    share = poc * pairs  # pairs per cell: the whole parts, then the largest remainders
    per_cell = np.floor(share).astype(np.int64)
    extra = pairs - int(per_cell.sum())
    if extra > 0:
        per_cell[np.argsort(-(share - per_cell), kind="stable")[:extra]] += 1
    cells = np.repeat(np.arange(poc.size), per_cell)
    weights = poc[cells] / per_cell[cells]  # each cell keeps its mass
    rows, cols = np.divmod(cells, grid.shape[1])
    start = np.column_stack([grid.origin_ne[0] + (rows + rng.random(pairs)) * grid.cell_m,
                             grid.origin_ne[1] + (cols + rng.random(pairs)) * grid.cell_m])
    current, frame = np.asarray(current_ne, float), np.asarray(frame_drift_ne, float)
    if leeway is None:
        mean, scatter = np.zeros((pairs, 2)), np.zeros((pairs, 2))
    else:
        (_, right, cov), (_, left, _) = leeway_modes(wind, leeway)
        mean = np.where((np.arange(pairs) % 2 == 0)[:, None], right, left)  # each pair: this side and the other
        scatter = rng.standard_normal((pairs, 2)) @ np.linalg.cholesky(cov + 1e-18 * np.eye(2)).T
    if times[0] < 0:
        raise BadInputError("drift_particles", "times start at launch or later")
    t = times[None, :, None]
    walk = 0.0
    if diffusivity > 0:
        steps = np.sqrt(2.0 * diffusivity * np.diff(times, prepend=0.0))[None, :, None]
        walk = np.cumsum(rng.standard_normal((pairs, times.size, 2)) * steps, axis=1)
    base = start[:, None, :] + (current - frame)[None, None, :] * t
    motion = scatter[:, None, :] * t + walk
    if leeway is None:
        first, second = base + motion, base - motion
    else:
        other = np.where((np.arange(pairs) % 2 == 0)[:, None], left, right)
        first = base + mean[:, None, :] * t + motion
        second = base + other[:, None, :] * t - motion
    positions = np.concatenate([first, second])
    return DriftParticles(times, positions, np.concatenate([weights, weights]))


# ------------------------------------------------------------------ OpenDrift's particles
@dataclass(frozen=True)
class Trajectories:
    """Particles of a drift model run: ``times_s`` (T,) seconds after the run's first
    output time; ``lat_deg``, ``lon_deg`` (P, T), NaN where a particle is not (yet, or no
    longer) in the run."""

    times_s: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray


_HDF5 = b"\x89HDF\r\n\x1a\n"
_UNITS = {"second": 1.0, "seconds": 1.0, "sec": 1.0, "secs": 1.0, "s": 1.0, "minute": 60.0, "minutes": 60.0,
          "min": 60.0, "mins": 60.0, "hour": 3600.0, "hours": 3600.0, "h": 3600.0, "hr": 3600.0, "hrs": 3600.0,
          "day": 86400.0, "days": 86400.0, "d": 86400.0}


def _text(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.dtype.kind in "SU":
        return "".join(_text(v) for v in value.ravel())
    return str(value)


def _netcdf_variables(path: Path, names: tuple[str, ...]) -> dict[str, tuple[np.ndarray, dict]]:
    """The named variables (data, attributes) of a netCDF-3 file (scipy) or a netCDF-4
    (HDF5) file (h5py); missing ones are left out."""
    field = "--drift-netcdf"
    try:
        with open(path, "rb") as stream:
            magic = stream.read(8)
    except OSError as error:
        raise BadInputError(field, f"cannot be read: {error.strerror or error}", str(path)) from None
    found = {}
    if magic[:3] == b"CDF":
        from scipy.io import netcdf_file

        try:
            with netcdf_file(str(path), "r", mmap=False, maskandscale=False) as data:
                for name in names:
                    if name in data.variables:
                        variable = data.variables[name]
                        found[name] = (np.array(variable.data), dict(variable._attributes))
        except (ValueError, TypeError, OSError, IndexError, KeyError) as error:
            raise BadInputError(field, f"is not a readable netCDF file: {error}", str(path)) from None
        return found
    if magic == _HDF5:
        try:
            import h5py
        except ImportError:
            raise BadInputError(field, "is a netCDF-4 (HDF5) file: reading it needs h5py "
                                       "(pip install 'seacam[opendrift]')", str(path)) from None
        try:
            with h5py.File(path, "r") as data:
                for name in names:
                    if name in data and isinstance(data[name], h5py.Dataset):
                        found[name] = (np.array(data[name][()]), dict(data[name].attrs))
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise BadInputError(field, f"is not a readable netCDF-4 file: {error}", str(path)) from None
        return found
    raise BadInputError(field, "is not a netCDF file (neither netCDF-3 nor netCDF-4/HDF5)", str(path))


def _missing(values: np.ndarray, attrs: dict) -> np.ndarray:
    """Where a variable holds no value: its _FillValue or missing_value, non-finite, or
    beyond 1e30 (netCDF's default fill 9.97e36 is not always written as an attribute)."""
    values = np.asarray(values, float)
    missing = ~np.isfinite(values) | (np.abs(values) > 1e30)
    for key in ("_FillValue", "missing_value"):
        if key in attrs:
            for fill in np.atleast_1d(np.asarray(attrs[key], float)):
                missing |= values == fill
    return missing


def read_trajectories(path: Path) -> Trajectories:
    """The particles of an OpenDrift run's CF trajectory netCDF file: ``lon``, ``lat``
    (trajectory, time) in degrees, ``time`` (time) in ``<units> since <epoch>``, and
    ``status`` (trajectory, time; a particle counts where its status is set and >= 0,
    i.e. active, stranded or otherwise placed, not before it is seeded)."""
    path = Path(path)
    field = "--drift-netcdf"
    variables = _netcdf_variables(path, ("lon", "lat", "time", "status"))
    for name in ("lon", "lat", "time"):
        if name not in variables:
            raise BadInputError(field, f"has no variable {name!r} (an OpenDrift trajectory file has lon, lat, "
                                       "time and status)", str(path))
    time, time_attrs = variables["time"]
    units = _text(time_attrs.get("units", ""))
    match = re.match(r"\s*([A-Za-z]+)\s+since\s+\S", units)
    if match is None or match.group(1).lower() not in _UNITS:
        raise BadInputError(field, f"time units must be '<seconds|minutes|hours|days> since <epoch>', got {units!r}",
                            str(path))
    time = np.asarray(time, float).ravel()
    if time.size < 1 or _missing(time, time_attrs).any() or np.any(np.diff(time) <= 0):
        raise BadInputError(field, "time must be set at every step and increase", str(path))
    times_s = (time - time[0]) * _UNITS[match.group(1).lower()]
    arrays = {}
    for name in ("lat", "lon") + (("status",) if "status" in variables else ()):
        values, attrs = variables[name]
        values = np.asarray(values)
        if values.ndim != 2 or time.size not in values.shape:
            raise BadInputError(field, f"{name} must be (trajectory, time), got shape {values.shape}", str(path))
        if values.shape[1] != time.size:  # (time, trajectory), as some writers store it
            values = values.T
        missing = _missing(values, attrs)
        scale, offset = float(np.asarray(attrs.get("scale_factor", 1.0))), float(np.asarray(attrs.get("add_offset", 0.0)))
        arrays[name] = np.where(missing, np.nan, values.astype(float) * scale + offset)
    lat, lon = arrays["lat"], arrays["lon"]
    if lat.shape != lon.shape:
        raise BadInputError(field, f"lat {lat.shape} and lon {lon.shape} differ", str(path))
    invalid = ~((np.abs(lat) <= 90.0) & (np.abs(lon) <= 360.0))
    if "status" in arrays:
        invalid |= ~(arrays["status"] >= 0)
    lat, lon = np.where(invalid, np.nan, lat), np.where(invalid, np.nan, lon)
    if not np.isfinite(lat).any():
        raise BadInputError(field, "holds no particle position", str(path))
    return Trajectories(times_s, lat, lon)


def _particles_ne(trajectories: Trajectories, frame) -> np.ndarray:
    """(P, T, 2) north, east of every particle in the local ``frame`` (NaN where none)."""
    lat, lon = trajectories.lat_deg, trajectories.lon_deg
    valid = np.isfinite(lat) & np.isfinite(lon)
    ne = np.full((*lat.shape, 2), np.nan)
    if valid.any():
        lon_near = (lon[valid] - frame.lon_deg + 180.0) % 360.0 - 180.0 + frame.lon_deg
        ne[valid] = frame.geodetic_to_ned(lat[valid], lon_near, np.zeros(int(valid.sum())))[:, :2]
    return ne


def mean_drift_ne(trajectories: Trajectories, frame, offset_s: float, duration_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The particles' centroid (2,) north, east in ``frame`` at launch (``offset_s`` into
    the run) and its mean velocity (2,) m/s over the mission (a least-squares line through
    the centroids of the steps from launch to ``duration_s`` after; zero with one step)."""
    ne = _particles_ne(trajectories, frame)
    counts = np.isfinite(ne[..., 0]).sum(axis=0)
    with np.errstate(invalid="ignore"):
        centroids = np.nansum(np.nan_to_num(ne), axis=0) / np.maximum(counts, 1)[:, None]
    t = trajectories.times_s - offset_s
    have = counts > 0
    window = have & (t >= -1e-9) & (t <= duration_s + 1e-9)
    if window.sum() < 2:  # the run's steps are farther apart than the mission: its nearest steps
        near = np.flatnonzero(have)
        window = np.zeros_like(have)
        window[near[np.argsort(np.abs(t[near]))[:2]]] = True
    tw, cw = t[window], centroids[window]
    if len(tw) < 2:
        return cw[0], np.zeros(2)
    slope = np.polyfit(tw, cw, 1)  # (2, 2): slope then intercept per axis
    return slope[1], slope[0]


def opendrift_particles(trajectories: Trajectories, frame, offset_s: float = 0.0,
                        frame_drift_ne=(0.0, 0.0)) -> DriftParticles:
    """The particles of an OpenDrift run as a drift: north, east in the local ``frame``
    (origin at the datum), taken in the frame moving at ``frame_drift_ne`` (m/s), with
    times in seconds after a launch ``offset_s`` into the run; every particle that is
    ever placed weighs the same (a particle not in the water at a time, not yet seeded
    or no longer active, is nowhere then)."""
    offset = finite("offset_s", offset_s)
    if not 0.0 <= offset <= trajectories.times_s[-1]:
        raise BadInputError("offset_s", f"must be within the run's {trajectories.times_s[-1] / 60.0:g} min, "
                                        f"got {offset / 60.0:g} min")
    ne = _particles_ne(trajectories, frame)
    placed = np.isfinite(ne[..., 0]).any(axis=1)
    ne = ne[placed]
    _check_size(ne.shape[0], ne.shape[1], "drift_netcdf")
    times = trajectories.times_s - offset
    ne -= np.asarray(frame_drift_ne, float)[None, None, :] * times[None, :, None]
    return DriftParticles(times, ne, np.ones(ne.shape[0]))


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
