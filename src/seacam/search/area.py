"""IAMSAR search area and probability-of-containment (POC) map (thesis A.3, A.7.2-A.7.3).

Frame: a local north-east plane in metres with its origin at the datum. A
:class:`SearchGrid` holds ``rewards[i, j]`` for cell row ``i`` (counted northwards from
the southern edge) and column ``j`` (counted eastwards from the western edge); the
rewards are the POC of each cell and sum to 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.special import erf

from seacam.errors import BadInputError
from seacam.terrain.raster_io import read_raster
from seacam.validate import in_range, positive

__all__ = [
    "ENDURANCE_FRACTION", "IAMSAR_SIGMA_FRACTION", "SearchGrid", "search_effort_m2",
    "total_effort_m2", "square_side_m", "sweep_width_from_camera", "iamsar_table_a1",
    "poc_normal", "poc_eq_a19", "square_grid", "load_poc_map",
]

#: IAMSAR: search endurance is 85% of the on-scene endurance (A.3.1).
ENDURANCE_FRACTION = 0.85
#: Standard deviation of the IAMSAR single-point-datum distribution as a fraction of the
#: square's side: fitting an integrated circular normal to the 12 x 12 table of fig. A.1
#: gives sigma = 1.70 table cells of 12 (max cell error 0.006 percentage points).
IAMSAR_SIGMA_FRACTION = 1.70 / 12.0
#: Eq. A.19's fitted normal: 2 sigma^2 = 108.28 cells^2 on the 48-cell side.
A19_SIGMA_CELLS = math.sqrt(108.28 / 2.0)


@dataclass(frozen=True)
class SearchGrid:
    """A square-celled search grid around a datum.

    Parameters
    ----------
    rewards : (M, N) float array
        POC of each cell (row i northwards, column j eastwards), non-negative, sum 1.
    cell_m : float
        Cell width r_e in metres.
    origin_ne : (2,) float
        North and east of the grid's south-west corner relative to the datum, metres.
    """

    rewards: np.ndarray
    cell_m: float
    origin_ne: tuple[float, float]

    def __post_init__(self):
        rewards = np.asarray(self.rewards, dtype=np.float64)
        if rewards.ndim != 2 or min(rewards.shape) < 1:
            raise BadInputError("poc_map", f"must be a 2-D grid, got shape {rewards.shape}")
        if not np.all(np.isfinite(rewards)):
            raise BadInputError("poc_map", "contains non-finite values")
        if np.any(rewards < 0):
            raise BadInputError("poc_map", f"must be >= 0, got minimum {rewards.min():g}")
        total = rewards.sum()
        if total <= 0:
            raise BadInputError("poc_map", "sums to zero")
        positive("cell_m", self.cell_m)
        object.__setattr__(self, "rewards", np.ascontiguousarray(rewards / total))
        object.__setattr__(self, "origin_ne", (float(self.origin_ne[0]), float(self.origin_ne[1])))

    def with_rewards(self, rewards) -> "SearchGrid":
        """This grid holding ``rewards`` (M, N) as given, not renormalised: the POC of a
        moving map at one time (seacam.search.drift), whose sum is below 1 by the
        probability that lies outside the grid then."""
        rewards = np.ascontiguousarray(rewards, dtype=np.float64)
        if rewards.shape != self.shape:
            raise BadInputError("poc_map", f"must be {self.shape}, got {rewards.shape}")
        grid = object.__new__(SearchGrid)
        for name, value in (("rewards", rewards), ("cell_m", self.cell_m), ("origin_ne", self.origin_ne)):
            object.__setattr__(grid, name, value)
        return grid

    @property
    def shape(self) -> tuple[int, int]:
        return self.rewards.shape

    @property
    def size_m(self) -> tuple[float, float]:
        """(north_m, east_m) extent of the grid."""
        return self.shape[0] * self.cell_m, self.shape[1] * self.cell_m

    @property
    def area_m2(self) -> float:
        return self.size_m[0] * self.size_m[1]

    def cell_centres_ne(self) -> np.ndarray:
        """(M, N, 2) north, east of every cell centre relative to the datum, metres."""
        north = self.origin_ne[0] + (np.arange(self.shape[0]) + 0.5) * self.cell_m
        east = self.origin_ne[1] + (np.arange(self.shape[1]) + 0.5) * self.cell_m
        return np.stack(np.meshgrid(north, east, indexing="ij"), axis=-1)

    def corners_ne(self) -> np.ndarray:
        """(5, 2) closed outline of the grid (SW, SE, NE, NW, SW), metres from the datum."""
        n0, e0 = self.origin_ne
        n1, e1 = n0 + self.size_m[0], e0 + self.size_m[1]
        return np.array([[n0, e0], [n0, e1], [n1, e1], [n1, e0], [n0, e0]])


def search_effort_m2(speed_mps: float, endurance_s: float, sweep_width_m: float,
                     fraction: float = ENDURANCE_FRACTION) -> float:
    """Search effort Z_a = V T W of one facility (eq. A.13), T = fraction x endurance.

    Parameters are the search speed V (m/s), the on-scene endurance (s) and the sweep
    width W (m); returns m^2.
    """
    speed = positive("speed_mps", speed_mps)
    endurance = positive("endurance_s", endurance_s)
    width = positive("sweep_width_m", sweep_width_m)
    fraction = in_range("fraction", fraction, 1e-6, 1.0)
    return speed * fraction * endurance * width


def total_effort_m2(efforts_m2) -> float:
    """Total available effort Z_ta, the sum over facilities (eq. A.14), m^2."""
    efforts = [positive("effort_m2", z) for z in efforts_m2]
    if not efforts:
        raise BadInputError("efforts_m2", "needs at least one facility")
    return float(sum(efforts))


def square_side_m(total_effort_m2_: float) -> float:
    """Side of the square search area of a single-point datum, sqrt(Z_ta) (POD = 1), m."""
    return math.sqrt(positive("total_effort_m2", total_effort_m2_))


def sweep_width_from_camera(camera, altitude_m: float) -> tuple[float, float]:
    """Sweep width W and sensor radius R_e (m) of a nadir ``camera`` (a
    :class:`~seacam.geometry.cameras.CameraSpec`) at ``altitude_m`` above the sea.

    W is the across-track footprint; R_e is the radius of the circle inscribed in the
    footprint (half its smaller side), as section A.4 defines the sensor radius.
    """
    across_m, along_m = camera.intrinsics.nadir_footprint_m(altitude_m)
    return across_m, 0.5 * min(across_m, along_m)


def iamsar_table_a1() -> np.ndarray:
    """The IAMSAR 12 x 12 single-point-datum POC table of fig. A.1, as fractions.

    (The thesis's OCR slips ``2.5,1%`` and ``3.52%/`` are read as 2.51% and 3.52%.)
    """
    quarter = np.array([
        [0.00, 0.00, 0.00, 0.01, 0.02, 0.03],
        [0.00, 0.01, 0.02, 0.06, 0.12, 0.17],
        [0.00, 0.02, 0.09, 0.24, 0.47, 0.65],
        [0.01, 0.06, 0.24, 0.65, 1.28, 1.79],
        [0.02, 0.12, 0.47, 1.28, 2.51, 3.52],
        [0.03, 0.17, 0.65, 1.79, 3.52, 4.93],
    ])
    half = np.hstack([quarter, quarter[:, ::-1]])
    return np.vstack([half, half[::-1]]) / 100.0


def poc_normal(shape: tuple[int, int], cell_m: float, sigma_m: float,
               datum_ne: tuple[float, float] = (0.0, 0.0)) -> SearchGrid:
    """POC of a circular normal distribution integrated over each cell, renormalised to
    the grid (IAMSAR single-point datum). The grid is centred on the origin.

    Parameters
    ----------
    shape : (M, N) cells; cell_m : cell width (m); sigma_m : standard deviation (m);
    datum_ne : mean of the distribution relative to the grid centre (m).
    """
    rows, cols = int(shape[0]), int(shape[1])
    if rows < 1 or cols < 1:
        raise BadInputError("shape", f"must be at least 1 x 1, got {shape}")
    cell = positive("cell_m", cell_m)
    sigma = positive("sigma_m", sigma_m)
    origin = (-rows * cell / 2.0, -cols * cell / 2.0)

    def marginal(count, start, mean):
        edges = start + np.arange(count + 1) * cell - mean
        return np.diff(0.5 * erf(edges / (sigma * math.sqrt(2.0))))

    p_north = marginal(rows, origin[0], datum_ne[0])
    p_east = marginal(cols, origin[1], datum_ne[1])
    return SearchGrid(np.outer(p_north, p_east), cell, origin)


def poc_eq_a19(shape: tuple[int, int] = (48, 48), cell_m: float = 100.0) -> SearchGrid:
    """The thesis's fitted reward map, eq. A.19, scaled to any grid (exact on 48 x 48):

    phi_mn = 0.002946 exp(-((m - 23.5)^2 + (n - 23.5)^2) / 108.28)   on 48 x 48,

    i.e. a normal of sigma = 7.358 cells; other grids keep sigma at the same fraction of
    their side. Renormalised to sum 1 (on 48 x 48 the raw formula sums to 0.99995).
    """
    rows, cols = int(shape[0]), int(shape[1])
    if rows < 1 or cols < 1:
        raise BadInputError("shape", f"must be at least 1 x 1, got {shape}")
    s_m = A19_SIGMA_CELLS * rows / 48.0
    s_n = A19_SIGMA_CELLS * cols / 48.0
    m = np.arange(rows) - (rows - 1) / 2.0
    n = np.arange(cols) - (cols - 1) / 2.0
    rewards = 0.002946 * np.exp(-(m[:, None] ** 2 / (2 * s_m**2) + n[None, :] ** 2 / (2 * s_n**2)))
    return SearchGrid(rewards, positive("cell_m", cell_m), (-rows * cell_m / 2.0, -cols * cell_m / 2.0))


def square_grid(side_m: float, cell_m: float = 100.0, model: str = "a19") -> SearchGrid:
    """Square grid of ``round(side / cell)`` cells a side centred on the datum.

    ``model``: ``"a19"`` (the thesis's fitted map, default) or ``"iamsar"`` (the normal
    that reproduces fig. A.1, sigma = 0.1417 x side).
    """
    side = positive("side_m", side_m)
    cell = positive("cell_m", cell_m)
    count = max(1, int(round(side / cell)))
    if model == "a19":
        return poc_eq_a19((count, count), cell)
    if model == "iamsar":
        return poc_normal((count, count), cell, IAMSAR_SIGMA_FRACTION * count * cell)
    raise BadInputError("poc_model", f"must be 'a19' or 'iamsar', got {model!r}")


def load_poc_map(path: Path, cell_m: float | None = None) -> tuple[SearchGrid, tuple[float, float] | None]:
    """Read a user POC map: CSV (rows of numbers, first row = northern edge) or GeoTIFF.

    Returns the grid centred on the datum (the map's centre) and, for a GeoTIFF, the
    (lat_deg, lon_deg) of its centre; a CSV needs ``cell_m``. Nodata counts as 0;
    negative or non-finite values are an error. The map is renormalised to sum 1.
    """
    path = Path(path)
    if not path.is_file():
        raise BadInputError("poc_map", f"file not found: {path}")
    suffix = path.suffix.lower()
    centre = None
    if suffix in (".tif", ".tiff"):
        raster = read_raster(path, "poc_map")
        values = raster.values.astype(np.float64).filled(0.0)
        metres = raster.metres_per_unit
        if metres is None:
            raise BadInputError("poc_map", "GeoTIFF must be in a projected CRS (metres or feet)", str(path))
        res_x, res_y = abs(raster.transform.a), abs(raster.transform.e)
        if not math.isclose(res_x, res_y, rel_tol=1e-6):
            raise BadInputError("poc_map", f"cells must be square, got {res_x} x {res_y}", str(path))
        centre = raster.centre_lat_lon_deg()
        cell_m = float(res_x) * metres  # cells in metres whatever the CRS unit (US survey feet)
    elif suffix in (".csv", ".txt"):
        try:  # UTF-8, with or without the byte-order mark spreadsheets write
            values = np.loadtxt(path, delimiter=",", ndmin=2, dtype=np.float64, encoding="utf-8-sig")
        except UnicodeDecodeError as error:
            raise BadInputError("poc_map", f"not UTF-8 text (byte {error.start})", str(path)) from None
        except ValueError as error:
            raise BadInputError("poc_map", f"not a numeric CSV grid: {error}", str(path)) from None
        if cell_m is None:
            raise BadInputError("cell_m", "a CSV POC map needs the cell width", str(path))
    else:
        raise BadInputError("poc_map", f"must be .csv or .tif, got {path.name}")
    if not np.all(np.isfinite(values)):
        raise BadInputError("poc_map", "contains non-finite values", str(path))
    if np.any(values < 0):
        raise BadInputError("poc_map", f"must be >= 0, got minimum {values.min():g}", str(path))
    rewards = values[::-1]  # file rows run north to south; grid rows run northwards
    rows, cols = rewards.shape
    grid = SearchGrid(rewards, cell_m, (-rows * cell_m / 2.0, -cols * cell_m / 2.0))
    return grid, centre
