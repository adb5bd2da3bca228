"""Skyline elements (thesis 3.2.1): per true azimuth, the DSM element that hides all others.

From the camera, ``n_lines`` radial elevation profiles run to the edge of the DSM (or a
drawing distance) in equally spaced TRUE azimuths. Each profile follows the DSM's drawn
surface (:meth:`seacam.terrain.dsm.Dsm.drawn`: the cubic-spline reconstruction of its
cell means or point heights, sampled twice as finely, or the grid itself for a "bilinear"
DSM) bilinearly between cell centres and keeps its point of greatest apparent elevation
angle: the last rise of the ray march (:func:`seacam.terrain.ray_march.march_profile`,
shared with the skyline renderer of :mod:`seacam.sim.skyline`).
By default that maximum is found exactly: along a line the bilinear surface is quadratic
within each cell, so the profile is evaluated where it crosses each row and column of
cell centres and at the vertex of each concave piece (an exact equivalent of a Bresenham
walk, with sub-cell positions); fixed-step bilinear or nearest-cell sampling is kept for
comparison. The elevation is computed exactly on the (effective, refracting) sphere:

    up    = (h - a) - (R_e + h) (1 - cos g)      # = cos(g) * e_relative of eq. 3.1
    horiz = (R_e + h) sin g                      # g = ground distance / R_e
    elevation = atan2(up, horiz)

with ``a`` the camera's altitude, ``h`` the element's height and R_e = R / (1 - k) the
effective radius (refraction coefficient k). Where nothing rises above the sea horizon,
the element is the sea horizon itself (elevation = minus the dip, eq. 4.3).

Paths: a grid's north is not true north (meridian convergence is ~5 deg in UTM 33 at
20 E, 70 N) and its cells are not exactly their nominal size (scale factor k). Two ways of
laying the profile on the grid are offered:

``"geodesic"`` (default)
    the profile follows the geodesic from the camera in the true azimuth: a few nodes
    (``geodesic_nodes`` segments, refined near the camera) are computed exactly with pyproj (Geod.fwd, then the CRS), the
    profile runs straight on the grid between them, and distances are the geodesic ones.
    Works for any projected CRS; the polyline lies within centimetres of the geodesic.
``"grid"``
    the fast corrected-grid method: a straight grid line in grid bearing
    ``azimuth - convergence(camera)``, distances scaled by the point scale factor (pyproj
    ``Proj.get_factors``) along it. It ignores the curvature of the geodesic's image on
    the grid (the arc-to-chord correction, ~ dN (2E1 + E2) / (6 R^2) rad for a path from
    easting E1 to E2 off the central meridian), which grows with the distance from the
    central meridian and the length of the profile; see docs/dsm_and_skylines.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pyproj
from numba import njit

from seacam.errors import BadInputError
from seacam.geometry import (
    DEFAULT_REFRACTION,
    GEOD,
    crs_to_geodetic,
    effective_radius_m,
    horizon_dip_rad,
    local_radius_m,
)
from seacam.geometry.geodesy import transformer
from seacam.terrain.dsm import Dsm
from seacam.terrain.ray_march import BILINEAR, EXACT, NEAREST, march_profile, new_rises
from seacam.validate import finite, in_range, positive

_MODES = {"exact": EXACT, "bilinear": BILINEAR, "nearest": NEAREST}

__all__ = ["SkylineConfig", "SkylineElements", "skyline_elements", "profile_nodes", "elements_of_maxima"]


@dataclass(frozen=True)
class SkylineConfig:
    """How skyline elements are searched.

    n_lines: number of profiles (equally spaced true azimuths from 0).
    refraction: coefficient k of the effective earth R / (1 - k); 0 = geometric (thesis).
    max_distance_m: drawing distance (None: to the DSM's edge).
    sampling: "exact" (the bilinear surface's maximum along the profile, found where the
        profile crosses rows and columns of cell centres), "bilinear" (bilinear samples
        every ``step_cells``) or "nearest" (the nearest cell every ``step_cells``, like the
        thesis's Bresenham walk; for comparison).
    step_cells: sample spacing of "bilinear" and "nearest", in cells of the drawn grid
        (``dsm.drawn()``: half the DSM's cells when it is refined).
    path: "geodesic" (exact) or "grid" (straight grid line corrected for convergence/scale).
    geodesic_nodes: equal segments per profile between exact nodes (>= 2; the first is
        subdivided towards the camera).
    """

    n_lines: int = 2000
    refraction: float = DEFAULT_REFRACTION
    max_distance_m: float | None = None
    step_cells: float = 0.5
    sampling: str = "exact"
    path: str = "geodesic"
    geodesic_nodes: int = 16

    def __post_init__(self):
        if int(self.n_lines) != self.n_lines or self.n_lines < 1:
            raise BadInputError("n_lines", f"must be a positive integer, got {self.n_lines!r}")
        in_range("refraction", self.refraction, -1.0, 0.99)
        if self.max_distance_m is not None:
            positive("max_distance_m", self.max_distance_m)
        in_range("step_cells", self.step_cells, 0.01, 4.0)
        if self.sampling not in _MODES:
            raise BadInputError("sampling", f"must be one of {sorted(_MODES)}, got {self.sampling!r}")
        if self.path not in ("geodesic", "grid"):
            raise BadInputError("path", f"must be 'geodesic' or 'grid', got {self.path!r}")
        if int(self.geodesic_nodes) != self.geodesic_nodes or self.geodesic_nodes < 2:
            raise BadInputError("geodesic_nodes", f"must be an integer >= 2, got {self.geodesic_nodes!r}")


@dataclass(frozen=True)
class SkylineElements:
    """Per true azimuth, the DSM element that hides all others seen from the camera.

    Arrays have shape (n,). Azimuths are TRUE (clockwise from true north), radians;
    elevations are apparent (refraction applied), radians, minus the horizon dip where
    only sea is seen.
    """

    azimuth_rad: np.ndarray
    elevation_rad: np.ndarray
    ground_distance_m: np.ndarray   # ellipsoidal distance camera foot -> element
    height_m: np.ndarray            # DSM height of the element (0 for the sea horizon)
    is_sea_horizon: np.ndarray      # bool
    element_lat_deg: np.ndarray
    element_lon_deg: np.ndarray
    lat_deg: float                  # camera
    lon_deg: float
    alt_m: float
    refraction: float
    radius_m: float                 # local earth radius used (Gaussian mean, WGS84)
    max_distance_m: float | None = None
    dsm_cell_m: float | None = None  # cell of the DSM they came from (before its refinement)
    dsm_roughness_m: np.ndarray | None = None  # that DSM's Dsm.roughness_at_m at each element (0: sea)

    def __len__(self) -> int:
        return len(self.azimuth_rad)

    def directions_ned(self) -> np.ndarray:
        """(n, 3) unit apparent lines of sight from the camera to the elements, NED."""
        ce = np.cos(self.elevation_rad)
        return np.column_stack([ce * np.cos(self.azimuth_rad), ce * np.sin(self.azimuth_rad),
                                -np.sin(self.elevation_rad)])

    @property
    def horizon_dip_rad(self) -> float:
        return horizon_dip_rad(self.alt_m, self.radius_m, self.refraction)


# ------------------------------------------------------------------------ paths
def _grid_exit_length(dsm: Dsm, row0: float, col0: float, drow: np.ndarray, dcol: np.ndarray):
    """Index-space length from (row0, col0) along unit directions to the grid's last centres."""
    rows, cols = dsm.shape
    with np.errstate(divide="ignore", invalid="ignore"):
        tr = np.where(drow > 0, (rows - 1 - row0) / drow, np.where(drow < 0, -row0 / drow, np.inf))
        tc = np.where(dcol > 0, (cols - 1 - col0) / dcol, np.where(dcol < 0, -col0 / dcol, np.inf))
    return np.minimum(tr, tc)


def _node_fractions(segments: int) -> np.ndarray:
    """Node positions along a profile, as fractions of its length: ``segments`` equal parts,
    the first one halved five times towards the camera. A chord of length L leaves its
    geodesic's direction by ~kappa L / 2 at its start, so short chords near the camera keep
    the azimuth of near elements exact too."""
    outer = np.arange(1, segments + 1) / segments
    inner = outer[0] * 2.0 ** -np.arange(5, 0, -1)
    return np.concatenate([[0.0], inner, outer])


def profile_nodes(dsm: Dsm, lat_deg: float, lon_deg: float, azimuth_rad: np.ndarray,
                  config: SkylineConfig):
    """Polyline nodes of each profile on the grid.

    Returns (node_row, node_col, node_dist_m), each (n, m): fractional grid indices and the
    ground (ellipsoidal) distance from the camera's foot at each node.
    """
    azimuth = np.asarray(azimuth_rad, dtype=np.float64)
    x0, y0 = dsm.position_xy(lat_deg, lon_deg)
    row0, col0 = (float(v) for v in dsm.rowcol_of(x0, y0))
    t = dsm.transform
    factors = pyproj.Proj(dsm.crs).get_factors(lon_deg, lat_deg)
    convergence = math.radians(factors.meridian_convergence)
    scale = math.sqrt(factors.meridional_scale * factors.parallel_scale)
    # grid bearing of the true azimuth at the camera; grid x east, y north
    bearing = azimuth - convergence
    dx, dy = np.sin(bearing), np.cos(bearing)
    dcol, drow = dx / t.a, dy / t.e
    norm = np.hypot(dcol, drow)
    length = _grid_exit_length(dsm, row0, col0, drow / norm, dcol / norm)  # index units
    metres_per_index = 1.0 / norm  # metres of grid per index unit along the direction
    grid_length_m = length * metres_per_index
    fraction = _node_fractions(int(config.geodesic_nodes))
    if config.path == "grid":
        s = grid_length_m[:, None] * fraction  # grid metres along the line
        x = x0 + dx[:, None] * s
        y = y0 + dy[:, None] * s
        lat, lon = crs_to_geodetic(x.ravel(), y.ravel(), dsm.crs)
        k = np.asarray(pyproj.Proj(dsm.crs).get_factors(lon, lat).parallel_scale).reshape(x.shape)
        k[:, 0] = scale
        # ground distance = integral of grid length / k (trapezoid between nodes)
        inv = 1.0 / k
        dist = np.concatenate([np.zeros((len(azimuth), 1)),
                               np.cumsum(0.5 * (inv[:, 1:] + inv[:, :-1]) * np.diff(s, axis=1), axis=1)],
                              axis=1)
        rows_, cols_ = dsm.rowcol_of(x, y)
        return rows_, cols_, dist
    # geodesic: exact nodes out to a little beyond where the straight line leaves the grid
    ground = grid_length_m / scale * 1.03 + 2.0 * dsm.cell_size_m
    if config.max_distance_m is not None:
        ground = np.minimum(ground, config.max_distance_m * 1.0001 + dsm.cell_size_m)
    dist = ground[:, None] * fraction
    lon, lat, _ = GEOD.fwd(np.full(dist.size, lon_deg), np.full(dist.size, lat_deg),
                           np.repeat(np.degrees(azimuth), len(fraction)), dist.ravel())
    x, y = transformer("EPSG:4326", dsm.crs.to_wkt()).transform(lon, lat)
    rows_, cols_ = dsm.rowcol_of(np.asarray(x).reshape(dist.shape), np.asarray(y).reshape(dist.shape))
    return rows_, cols_, dist


# ----------------------------------------------------------------------- kernel
@njit(cache=True)
def _skyline_kernel(grid, block_max, node_row, node_col, node_dist, step, alt, radius, h_max, max_dist,
                    mode, out_ratio, out_dist, out_height, out_row, out_col):
    """Per profile, its last rise (:func:`~seacam.terrain.ray_march.march_profile`): the
    sample with the greatest tan(elevation); -inf where none."""
    rises = new_rises()
    for i in range(node_row.shape[0]):
        n, _, rises = march_profile(grid, block_max, node_row[i], node_col[i], node_dist[i], step, alt,
                                    radius, h_max, max_dist, mode, rises)
        if n == 0:
            out_ratio[i] = -np.inf
            out_dist[i] = np.nan
            out_height[i] = np.nan
            out_row[i] = np.nan
            out_col[i] = np.nan
            continue
        out_ratio[i] = rises[n - 1, 0]
        out_dist[i] = rises[n - 1, 1]
        out_height[i] = rises[n - 1, 2]
        out_row[i] = rises[n - 1, 3]
        out_col[i] = rises[n - 1, 4]


# ------------------------------------------------------------------------ public
def skyline_elements(dsm: Dsm, lat_deg: float, lon_deg: float, alt_m: float,
                     config: SkylineConfig = SkylineConfig(),
                     azimuth_rad: np.ndarray | None = None) -> SkylineElements:
    """Skyline elements of a DSM seen from a camera (thesis 3.2.1, exact curvature).

    Parameters
    ----------
    dsm : Dsm
        Its drawn surface is used (``dsm.drawn()``, refined once and cached on ``dsm``).
    lat_deg, lon_deg : float
        Camera position, WGS84 degrees; must lie inside the DSM.
    alt_m : float
        Camera height above the sea, metres; must be above the DSM surface there.
    config : SkylineConfig
    azimuth_rad : (n,) float, optional
        True azimuths to use instead of ``config.n_lines`` equally spaced ones from 0.

    Returns
    -------
    SkylineElements
    """
    alt = finite("alt_m", alt_m)
    dsm.position_xy(lat_deg, lon_deg)  # inside the DSM (the message names the given grid)
    given = dsm
    dsm = dsm.drawn()
    x0, y0 = dsm.position_xy(lat_deg, lon_deg)
    ground = float(dsm.sample_bilinear(x0, y0))
    if alt <= 0 or (math.isfinite(ground) and alt <= ground):
        raise BadInputError("alt_m", f"the camera must be above the sea and the DSM surface "
                            f"({ground:.1f} m there), got {alt_m!r}", dsm.source)
    if azimuth_rad is None:
        azimuth = np.arange(config.n_lines) * (2.0 * math.pi / config.n_lines)
    else:
        azimuth = np.mod(np.asarray(azimuth_rad, dtype=np.float64).ravel(), 2.0 * math.pi)
    radius = local_radius_m(lat_deg)
    r_eff = effective_radius_m(radius, config.refraction)
    node_row, node_col, node_dist = profile_nodes(dsm, lat_deg, lon_deg, azimuth, config)
    n = len(azimuth)
    ratio, dist, height, row, col = (np.empty(n) for _ in range(5))
    max_dist = np.inf if config.max_distance_m is None else float(config.max_distance_m)
    _skyline_kernel(dsm.heights_m, dsm.block_max_m(), np.ascontiguousarray(node_row), np.ascontiguousarray(node_col),
                    np.ascontiguousarray(node_dist), float(config.step_cells), alt, r_eff,
                    dsm.max_height_m(), max_dist, _MODES[config.sampling],
                    ratio, dist, height, row, col)
    elements = elements_of_maxima(dsm, lat_deg, lon_deg, alt, azimuth, ratio, dist, height, row, col, radius,
                                  config.refraction)
    # the relief of the given grid (before its refinement) at each element
    sea = elements.is_sea_horizon
    x, y = dsm.xy_of(np.where(sea, 0.0, row), np.where(sea, 0.0, col))
    given_row, given_col = given.rowcol_of(x, y)
    rows_given, cols_given = given.shape
    roughness = given.roughness_at_m(np.clip(np.rint(given_row), 0, rows_given - 1),
                                     np.clip(np.rint(given_col), 0, cols_given - 1))
    return replace(elements, max_distance_m=config.max_distance_m, dsm_cell_m=given.cell_size_m,
                   dsm_roughness_m=np.where(sea, 0.0, roughness))


def elements_of_maxima(dsm: Dsm, lat_deg: float, lon_deg: float, alt_m: float, azimuth_rad: np.ndarray,
                       tan_elevation: np.ndarray, distance_m: np.ndarray, height_m: np.ndarray,
                       row: np.ndarray, col: np.ndarray, radius_m: float, refraction: float,
                       sea: np.ndarray | None = None) -> SkylineElements:
    """Skyline elements from each profile's last rise (:func:`~seacam.terrain.ray_march.march_profile`).

    Parameters
    ----------
    dsm : Dsm
        The drawn grid the profiles were marched on (``row``, ``col`` index it).
    lat_deg, lon_deg, alt_m : the camera (WGS84 degrees, metres above the sea).
    azimuth_rad, tan_elevation, distance_m, height_m, row, col : (n,) float
        Per profile its true azimuth and last rise (-inf / NaN where it has none).
    radius_m, refraction : the earth radius used and the refraction coefficient.
    sea : (n,) bool, optional
        Where the element is the sea horizon; default: where nothing rises above it (a
        sea-level sample never does: it can only touch it).
    """
    dip = horizon_dip_rad(alt_m, radius_m, refraction)
    if sea is None:
        sea = ~(tan_elevation > math.tan(-dip)) | ~(height_m > 0.0)
    elevation = np.where(sea, -dip, np.arctan(np.where(sea, 0.0, tan_elevation)))
    dist = np.where(sea, effective_radius_m(radius_m, refraction) * dip, distance_m)
    x, y = dsm.xy_of(np.where(sea, 0.0, row), np.where(sea, 0.0, col))
    lat, lon = (np.array(v, dtype=np.float64) for v in crs_to_geodetic(x, y, dsm.crs))
    if sea.any():
        lon_h, lat_h, _ = GEOD.fwd(np.full(sea.sum(), lon_deg), np.full(sea.sum(), lat_deg),
                                   np.degrees(azimuth_rad[sea]), dist[sea])
        lat[sea], lon[sea] = lat_h, lon_h
    return SkylineElements(azimuth_rad, elevation, dist, np.where(sea, 0.0, height_m), sea, lat, lon,
                           float(lat_deg), float(lon_deg), float(alt_m), float(refraction), float(radius_m))
