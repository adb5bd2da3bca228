"""The continuous surface behind a DSM's values: a cubic-spline reconstruction, resampled finer.

A skyline is the crest of the terrain, so how the surface between the values is drawn
matters: bilinear interpolation never rises above the highest value, and when the values
are cell MEANS (a coarse DSM made by averaging, GDAL's default ``AREA_OR_POINT=Area``)
every summit is already lowered by the averaging. On a 20 m DSM made by averaging a 10 m
one the two together sank the skylines of the attitude benchmark by 0.02-0.10 deg, most
on the near ridges, which tilts the skyline and shows up as roll.

:func:`refined_grid` reconstructs the surface as a C2 cubic B-spline s(x, y) and samples it
at the cell centres of a grid ``factor`` times finer, so that the exact bilinear ray march
then follows it closely (its own lowering of a summit shrinks with the square of the cell
size); :class:`SplineSampler` draws the same surface at scattered points, and
:func:`bilinear_at` the bilinear one. What the values are (``SURFACES``) is the DSM's
``surface``:

``"point"``  heights at the cell centres: s interpolates them (classical cubic-spline
    interpolation; the B-spline prefilter of order 3).
``"area"``   means over the cells: s is the cubic spline whose cell means equal them
    (histopolation: the box filter of the cubic B-spline is the quartic one, so the
    coefficients solve the order-4 B-spline system, ``scipy.ndimage.spline_filter1d``
    with ``order=4``).

Nodata stay nodata (the reconstruction fills them with their nearest value only to keep
the filters finite: a fine cell next to a nodata cell is nodata). The sea stays flat:
where the four coarse values around a fine cell are all at or below the sea (<= 0) the
fine cell keeps the bilinear value, and the spline is never let below the sea where the
data are not (a cliff's undershoot). The spline's cell means equal the values exactly; the
drawn grid departs from them where the limiter acts (next to steps and the sea).

Everything here works on arrays (heights, fractional indices), so that the record
(:mod:`seacam.terrain.dsm`) can draw itself with it and nothing here needs the record.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy import ndimage

from seacam.errors import BadInputError

__all__ = ["SURFACES", "refined_grid", "SplineSampler", "bilinear_at", "spline_coefficients"]

#: What a DSM's values are, i.e. how the terrain between them is drawn (:class:`~seacam.terrain.dsm.Dsm`).
SURFACES = ("area", "point", "bilinear")
_BAND_ROWS = 1024  # fine rows post-processed at a time (bounded temporaries)


def _cubic_bspline(x: np.ndarray) -> np.ndarray:
    """The centred cubic B-spline beta3(x)."""
    a = np.abs(x)
    return np.where(a < 1.0, 2.0 / 3.0 - a * a + 0.5 * a ** 3,
                    np.where(a < 2.0, (2.0 - a) ** 3 / 6.0, 0.0))


def spline_coefficients(heights: np.ndarray, surface: str) -> np.ndarray:
    """B-spline coefficients (float64) of the cubic surface through ("point") or with the
    cell means of ("area") a finite height grid."""
    order = 4 if surface == "area" else 3
    coefficients = np.asarray(heights, dtype=np.float64)
    for axis in (0, 1):
        coefficients = ndimage.spline_filter1d(coefficients, order=order, axis=axis, mode="mirror")
    return coefficients


def _phase_weights(factor: int) -> list[np.ndarray]:
    """Per sub-cell phase p, the 5 taps (offsets -2..2) of beta3 at the fine cell centre:
    fine cell factor * k + p is centred at coarse index k + (p + 0.5) / factor - 0.5."""
    offsets = np.arange(-2, 3)
    return [_cubic_bspline((p + 0.5) / factor - 0.5 - offsets) for p in range(factor)]


def _fill_nodata(heights: np.ndarray, source: str) -> tuple[np.ndarray, np.ndarray]:
    missing = ~np.isfinite(heights)
    if not missing.any():
        return heights, missing
    if missing.all():
        raise BadInputError("dsm", "has no data at all", source)
    nearest = ndimage.distance_transform_edt(missing, return_distances=False, return_indices=True)
    return heights[tuple(nearest)], missing


def refined_grid(heights: np.ndarray, surface: str, factor: int, source: str = "<memory>") -> np.ndarray:
    """The limited cubic-spline surface of a height grid sampled ``factor`` times finer.

    Parameters
    ----------
    heights : (rows, cols) float32
        Heights, metres; NaN where there is no data.
    surface : "area" | "point"
        What the values are (module docstring).
    factor : int
        Fine cells per coarse cell along each axis (>= 1).
    source : str
        Named in errors.

    Returns
    -------
    (rows * factor, cols * factor) float32
        The surface at the fine cell centres: fine cell ``factor * k + p`` is centred at
        coarse index ``k + (p + 0.5) / factor - 0.5`` along each axis.
    """
    rows, cols = heights.shape
    surface_of = SplineSampler(heights, surface, source)
    weights = _phase_weights(factor)
    fine = np.empty((rows * factor, cols * factor), dtype=np.float32)
    for p_row in range(factor):
        along_rows = ndimage.correlate1d(surface_of.coefficients, weights[p_row], axis=0, mode="mirror")
        for p_col in range(factor):
            fine[p_row::factor, p_col::factor] = ndimage.correlate1d(
                along_rows, weights[p_col], axis=1, mode="mirror")
    del along_rows
    # limited band by band (bounded temporaries)
    c0, fc = _lower_neighbour(cols, factor)
    for start in range(0, rows * factor, _BAND_ROWS):
        stop = min(rows * factor, start + _BAND_ROWS)
        r0, fr = _lower_neighbour(rows, factor, start, stop)
        fine[start:stop] = surface_of.limit(fine[start:stop], r0[:, None], fr[:, None], c0[None, :], fc[None, :])
    return fine


def _extrema(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(is_max, is_min): cells that top (bottom) their line along a row, a column or a
    diagonal: the nearest different value on each side, one cell off or, past one equal
    neighbour, two, is lower (higher). There a smooth surface may rise above (sink below)
    its samples; along a plateau three or more cells wide it may not."""
    padded = np.pad(values, 2, mode="edge")
    rows, cols = values.shape

    def shifted(dr, dc):
        return padded[2 + dr:2 + dr + rows, 2 + dc:2 + dc + cols]

    centre = shifted(0, 0)
    is_max = np.zeros(values.shape, dtype=bool)
    is_min = np.zeros(values.shape, dtype=bool)
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        near_a, near_b = shifted(dr, dc), shifted(-dr, -dc)
        side_a = np.where(near_a == centre, shifted(2 * dr, 2 * dc), near_a)
        side_b = np.where(near_b == centre, shifted(-2 * dr, -2 * dc), near_b)
        single = ~((near_a == centre) & (near_b == centre))
        is_max |= single & (side_a < centre) & (side_b < centre)
        is_min |= single & (side_a > centre) & (side_b > centre)
    return is_max, is_min


def _limited(spline, values, is_max, is_min, missing, r0, fr, c0, fc) -> np.ndarray:
    """The spline's heights limited by the four grid values around each point:

    * within their range unless one of them is an extremum (:func:`_extrema`): a cubic
      spline rings past a step (a 400 m cliff would grow a 23 m lip); only at a summit or
      a hollow in the data does the surface leave the range of its samples;
    * bilinear where all four are <= 0 (the sea stays flat), never below min(0, lowest);
    * NaN where one of them is nodata.

    ``r0``, ``c0``: index of the grid row/column below each point (broadcastable integer
    arrays, at most n - 2), ``fr``, ``fc``: the fractions towards the next one.
    """
    corners = []
    peak = hollow = near_missing = False
    for dr in (0, 1):
        for dc in (0, 1):
            index = (r0 + dr, c0 + dc)
            corners.append(values[index])
            peak = peak | is_max[index]
            hollow = hollow | is_min[index]
            near_missing = near_missing | missing[index]
    highest = np.maximum(np.maximum(corners[0], corners[1]), np.maximum(corners[2], corners[3]))
    lowest = np.minimum(np.minimum(corners[0], corners[1]), np.minimum(corners[2], corners[3]))
    out = np.minimum(spline, np.where(peak, np.inf, highest))
    out = np.maximum(out, np.where(hollow, np.minimum(lowest, 0.0), lowest))
    sea = highest <= 0.0
    if np.any(sea):
        top = corners[0] + (corners[1] - corners[0]) * fc
        bottom = corners[2] + (corners[3] - corners[2]) * fc
        out = np.where(sea, top + (bottom - top) * fr, out)
    return np.where(near_missing, np.nan, out)


class SplineSampler:
    """The limited cubic-spline surface of a height grid (``surface`` "area" or "point",
    as :func:`refined_grid` draws it) at scattered fractional (row, col) indices, cell
    centres at integers; NaN outside the grid of centres and next to nodata."""

    def __init__(self, heights: np.ndarray, surface: str, source: str = "<memory>"):
        if surface not in ("area", "point"):
            raise BadInputError("surface", f"must be 'area' or 'point', got {surface!r}", source)
        filled, self._missing = _fill_nodata(np.asarray(heights, dtype=np.float32), source)
        self._values = filled.astype(np.float32)
        self.coefficients = spline_coefficients(filled, surface)  # B-spline, float64
        self._is_max, self._is_min = _extrema(self._values)

    def limit(self, spline, r0, fr, c0, fc) -> np.ndarray:
        """:func:`_limited` against this grid: ``spline`` heights at points between rows
        r0, r0 + 1 and columns c0, c0 + 1 (fractions fr, fc; broadcastable arrays)."""
        return _limited(spline, self._values, self._is_max, self._is_min, self._missing, r0, fr, c0, fc)

    def __call__(self, row: np.ndarray, col: np.ndarray) -> np.ndarray:
        row, col = np.broadcast_arrays(np.asarray(row, dtype=np.float64), np.asarray(col, dtype=np.float64))
        shape = row.shape
        row, col = row.ravel(), col.ravel()
        rows, cols = self._values.shape
        inside = (row >= 0.0) & (col >= 0.0) & (row <= rows - 1) & (col <= cols - 1)
        r = np.where(inside, row, 0.0)
        c = np.where(inside, col, 0.0)
        spline = ndimage.map_coordinates(self.coefficients, [r, c], order=3, mode="mirror",
                                         prefilter=False)
        r0 = np.minimum(np.floor(r).astype(np.intp), rows - 2)
        c0 = np.minimum(np.floor(c).astype(np.intp), cols - 2)
        out = self.limit(spline, r0, r - r0, c0, c - c0)
        return np.where(inside, out, np.nan).reshape(shape)


def _lower_neighbour(n: int, factor: int, start: int = 0, stop: int | None = None):
    """For fine cells start..stop along an axis of ``n`` coarse cells: the coarse index of
    the lower of the two coarse centres around each fine centre (clamped at the edges) and
    the fraction towards the upper one (float32)."""
    stop = n * factor if stop is None else stop
    x = np.clip((np.arange(start, stop) + 0.5) / factor - 0.5, 0.0, n - 1)
    lower = np.minimum(np.floor(x).astype(np.intp), n - 2)
    return lower, (x - lower).astype(np.float32)


@njit(cache=True)
def bilinear_at(grid, row, col):
    """(n,) float64: ``grid`` (rows, cols) bilinear between cell centres at fractional
    indices ``row``, ``col`` ((n,) float64, centres at integers); NaN outside the grid of
    centres and where a neighbouring value is NaN."""
    out = np.empty(row.shape[0], dtype=np.float64)
    rows, cols = grid.shape
    for i in range(row.shape[0]):
        r, c = row[i], col[i]
        if not (r >= 0.0 and c >= 0.0 and r <= rows - 1 and c <= cols - 1):
            out[i] = np.nan
            continue
        r0 = min(int(r), rows - 2)
        c0 = min(int(c), cols - 2)
        fr, fc = r - r0, c - c0
        top = grid[r0, c0] * (1.0 - fc) + grid[r0, c0 + 1] * fc
        bottom = grid[r0 + 1, c0] * (1.0 - fc) + grid[r0 + 1, c0 + 1] * fc
        out[i] = top * (1.0 - fr) + bottom * fr
    return out
