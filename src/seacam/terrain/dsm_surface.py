"""The continuous surface behind a DSM's values: a cubic-spline reconstruction, resampled finer.

A skyline is the crest of the terrain, so how the surface between the values is drawn
matters: bilinear interpolation never rises above the highest value, and when the values
are cell MEANS (a coarse DSM made by averaging, GDAL's default ``AREA_OR_POINT=Area``)
every summit is already lowered by the averaging. On a 20 m DSM made by averaging a 10 m
one the two together sank the skylines of the attitude benchmark by 0.02-0.10 deg, most
on the near ridges, which tilts the skyline and shows up as roll.

:func:`refine_dsm` reconstructs the surface as a C2 cubic B-spline s(x, y) and samples it
at the cell centres of a grid ``factor`` times finer, so that the exact bilinear skyline
kernel then follows it closely (its own lowering of a summit shrinks with the square of
the cell size). What the values are is the DSM's ``surface``:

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
"""

from __future__ import annotations

import affine
import numpy as np
from scipy import ndimage

from seacam.errors import BadInputError
from seacam.terrain.dsm import SURFACES, Dsm

__all__ = ["refine_dsm", "SplineSampler", "MAX_REFINED_CELLS"]

# The refined grid is 4 bytes a cell (kept, cached on the DSM); making it needs ~50 bytes a
# coarse cell more for a while (float64 coefficients and filter passes, nodata indices):
# at the limit, 0.6 GB kept and ~2 GB at the peak.
MAX_REFINED_CELLS = 150_000_000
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


def refine_dsm(dsm: Dsm, factor: int = 2, surface: str | None = None) -> Dsm:
    """A DSM ``factor`` times finer sampling the cubic-spline surface of ``dsm``.

    Parameters
    ----------
    dsm : Dsm
    factor : int
        Fine cells per coarse cell along each axis (1: the surface at the cell centres,
        i.e. the values themselves for point heights).
    surface : "area" | "point" | None
        What the values are (module docstring); None: ``dsm.surface``. A "bilinear" DSM
        is returned unchanged (its bilinear surface is already the terrain).

    Returns
    -------
    Dsm
        Same CRS and outer edges, cells ``factor`` times smaller, ``surface="bilinear"``.
    """
    if int(factor) != factor or factor < 1:
        raise BadInputError("factor", f"must be a positive integer, got {factor!r}")
    factor = int(factor)
    surface = dsm.surface if surface is None else surface
    if surface not in SURFACES:
        raise BadInputError("surface", f"must be one of {', '.join(SURFACES)}, got {surface!r}")
    if surface == "bilinear" or (factor == 1 and surface == "point"):
        return dsm if dsm.surface == "bilinear" else dsm.with_surface("bilinear")
    rows, cols = dsm.shape
    n_fine = rows * cols * factor * factor
    if factor > 1 and n_fine > MAX_REFINED_CELLS:
        raise BadInputError("dsm", f"{rows} x {cols} cells refined {factor} x would be {n_fine:,} cells "
                            f"(at most {MAX_REFINED_CELLS:,}): crop it to the area in view, or draw it "
                            "bilinear (--dsm-surface bilinear)", dsm.source)
    surface_of = SplineSampler(dsm.heights_m, surface, dsm.source)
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
    t = dsm.transform
    transform = affine.Affine(t.a / factor, 0.0, t.c, 0.0, t.e / factor, t.f)
    return Dsm(fine, transform, dsm.crs, f"{dsm.source} (cubic {surface} surface, x{factor})",
               surface="bilinear")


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
    as :func:`refine_dsm` draws it) at scattered fractional (row, col) indices, cell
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
