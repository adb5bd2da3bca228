"""A generator of test DSMs: fractal coastal terrain with fjords, islands and sea at 0 m.

Spectral synthesis (power-law filtered white noise) makes three fields: a smooth one that
decides land and sea, a winding one whose zero lines become fjords, and a rough one for
the mountains' detail. The result is a grid like the Norwegian DOM10 (ETRS89 / UTM 33N,
10 m cells by default), seeded, with mountains up to ``max_height_m`` so that a skyline
has the varied shape a global yaw search needs, and the sea exactly 0 m.
"""

from __future__ import annotations

import math

import affine
import numpy as np
import pyproj
import scipy.fft

from seacam.terrain.dsm import Dsm
from seacam.errors import BadInputError
from seacam.geometry import geodetic_to_crs
from seacam.validate import in_range, positive

__all__ = ["generate_dsm", "fractal_field"]


def fractal_field(shape: tuple[int, int], beta: float, rng: np.random.Generator,
                  cutoff_cells: float | None = None) -> np.ndarray:
    """Zero-mean, unit-std Gaussian field (rows, cols) float32 with power spectrum 1/f^beta.

    ``cutoff_cells``: wavelengths longer than this many cells are damped (sets the largest
    feature size).
    """
    rows, cols = shape
    white = rng.standard_normal(shape, dtype=np.float32)
    spectrum = scipy.fft.rfft2(white, workers=1)
    fy = np.fft.fftfreq(rows).astype(np.float32)[:, None]
    fx = np.fft.rfftfreq(cols).astype(np.float32)[None, :]
    f2 = fy * fy + fx * fx
    f_min = 1.0 / (cutoff_cells if cutoff_cells else max(shape))
    f2 = np.maximum(f2, np.float32(f_min * f_min))
    spectrum *= f2 ** np.float32(-beta / 4.0)
    field = scipy.fft.irfft2(spectrum, s=shape, workers=1).astype(np.float32)
    field -= field.mean()
    field /= field.std() + np.float32(1e-12)
    return field


def generate_dsm(
    size_px: int = 1000,
    cell_m: float = 10.0,
    seed: int = 0,
    *,
    max_height_m: float = 1000.0,
    land_fraction: float = 0.55,
    fjord_width: float = 0.1,
    open_sea: bool = False,
    sea_radius_m: float | None = None,
    feature_m: float = 3000.0,
    center_lat_deg: float = 69.0,
    center_lon_deg: float = 16.0,
    crs: str = "EPSG:25833",
) -> Dsm:
    """Seeded fractal coast: mountains, fjords and islands, sea exactly 0 m.

    Parameters
    ----------
    size_px : int
        Grid size (square), cells; or pass a (rows, cols) tuple.
    cell_m : float
        Cell size, metres (10 like DOM10).
    seed : int
        Seed of the generator: the same seed gives the same terrain.
    max_height_m : float
        Height of the highest summit, metres.
    land_fraction : float
        Fraction of the grid that is land (before fjords are cut).
    fjord_width : float
        Relative width of the fjords (0 = none).
    open_sea : bool
        Flat sea at 0 m everywhere (no skyline but the sea horizon).
    sea_radius_m : float, optional
        Force open sea within this distance of the grid's centre (land only beyond).
    feature_m : float
        Horizontal size of the massifs, metres (sets the slopes).
    center_lat_deg, center_lon_deg : float
        Where the grid's centre lies (WGS84), placed in ``crs``.
    crs : str
        Projected CRS of the grid (ETRS89 / UTM 33N by default).
    """
    shape = (int(size_px), int(size_px)) if np.isscalar(size_px) else tuple(int(s) for s in size_px)
    if len(shape) != 2 or min(shape) < 8:
        raise BadInputError("size_px", f"must be at least 8 cells, got {size_px!r}")
    cell = positive("cell_m", cell_m)
    positive("max_height_m", max_height_m)
    in_range("land_fraction", land_fraction, 0.0, 1.0)
    in_range("fjord_width", fjord_width, 0.0, 1.0)
    target = pyproj.CRS.from_user_input(crs)
    x_c, y_c = geodetic_to_crs(center_lat_deg, center_lon_deg, target)
    rows, cols = shape
    left = math.floor((float(x_c) - cols * cell / 2) / cell) * cell
    top = math.floor((float(y_c) + rows * cell / 2) / cell) * cell
    transform = affine.Affine(cell, 0.0, left, 0.0, -cell, top)
    source = f"generate_dsm(size={shape}, cell={cell:g} m, seed={seed}, open_sea={open_sea})"
    if open_sea:
        return Dsm(np.zeros(shape, np.float32), transform, target, source, surface="bilinear")

    rng = np.random.default_rng(seed)
    # horizontal scale of the massifs in cells: a few km, whatever the cell size, so that
    # slopes stay mountain-like (median ~25 deg) at any resolution
    scale = max(8.0, min(float(max(shape)), feature_m / cell))
    base = fractal_field(shape, 3.4, rng, cutoff_cells=3.0 * scale)
    threshold = np.quantile(base, 1.0 - land_fraction) if land_fraction > 0 else np.inf
    land = base - np.float32(threshold)
    # fjords: channels along the zero lines of a winding field, cut below sea level
    if fjord_width > 0:
        winding = fractal_field(shape, 3.6, rng, cutoff_cells=2.0 * scale)
        land -= np.float32(2.0) * np.exp(-(winding / np.float32(fjord_width)) ** 2)
    rough = fractal_field(shape, 3.8, rng, cutoff_cells=scale)
    detail = fractal_field(shape, 3.0, rng, cutoff_cells=scale / 4.0)
    # islands and a ragged coast: the rough field perturbs the coastline a little
    land += np.float32(0.25) * rough + np.float32(0.02) * detail
    if sea_radius_m is not None:
        yy, xx = np.mgrid[0:rows, 0:cols].astype(np.float32)
        r = np.hypot(yy - rows / 2, xx - cols / 2) * np.float32(cell)
        land -= np.float32(5.0) * (r < np.float32(sea_radius_m))
    # heights rise from the shore over the massif's scale, peaks set by the rough field
    massif = np.tanh(np.maximum(land, 0.0) * np.float32(1.2))
    heights = massif * np.exp(np.float32(0.45) * rough + np.float32(0.04) * detail)
    heights = np.where(land > 0, heights, np.float32(0.0)).astype(np.float32)
    peak = float(heights.max())
    if peak > 0:
        heights *= np.float32(max_height_m / peak)
    heights[heights < 0.5] = 0.0  # no sub-metre skerries: the sea stays exactly 0
    return Dsm(heights, transform, target, source, surface="bilinear")
