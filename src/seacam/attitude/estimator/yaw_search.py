"""The vectorised core of the skyline attitude estimator (thesis 3.2.3-3.2.4).

Everything here works on batches of candidate attitudes at once: ``K`` candidates, each
seeing a window of ``W`` skyline elements, so one numpy pass projects ``K x W`` element
directions, compares them with the detected skyline and updates every candidate's roll
and pitch (eqs. 3.9-3.11). :mod:`seacam.attitude.estimator.estimate` builds the coarse-to-fine
yaw search and the least-squares refinement on top of it.

Frames: the thesis's world frame ``w`` (x east, y down, z north,
:func:`seacam.geometry.orientation.w_from_ned`) coincides with the camera frame at zero
attitude, so ``ned_from_camera = N0 Ry(yaw) Rx(pitch) Rz(roll)`` (eq. 3.7, ``N0`` =
``NED_FROM_ZERO_CAMERA``). The projection of a direction is the geometry's lens kernel
(:mod:`seacam.geometry.projection`: eq. 3.7's matrix, pinhole and distortion), called
inside the compiled loops below.

The residual of one element is ``v_detected(u) - v``: the detected skyline's row,
linearly interpolated at the synthetic point's column ``u``, minus the synthetic row
``v``. It is positive when the synthetic skyline lies above the detected one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from seacam.geometry.intrinsics import Distortion, Intrinsics
from seacam.geometry.orientation import w_from_ned
from seacam.geometry.projection import (
    camera_from_w_into,
    camera_to_pixel,
    lens_array,
    project_w_kernel,
    trusted_r2,
)

# Largest roll or pitch change of one update (eqs. 3.10-3.11), radians.
_MAX_STEP_RAD = math.radians(5.0)

__all__ = ["SkylineTable", "PreparedElements", "Candidates", "project_w", "evaluate", "residual_jacobian"]


class SkylineTable:
    """A detected skyline as a dense per-column lookup: rows and weights at integer columns.

    Parameters
    ----------
    columns, rows : (M,) float
        Skyline points in pixels (column u, row v); need not be sorted or dense.
    weights : (M,) float
        Confidence per point (>= 0). Weight-0 points (rows a detector filled in by
        interpolation) shape the search but carry no weight in the refinement.
    width : int
        Image width in pixels; the table covers columns 0 .. width-1.
    max_gap_px : float
        Gaps between given columns wider than this stay empty (NaN) instead of being
        bridged by interpolation.
    """

    def __init__(self, columns, rows, weights, width: int, max_gap_px: float):
        columns = np.asarray(columns, dtype=np.float64)
        rows = np.asarray(rows, dtype=np.float64)
        weights = np.asarray(weights, dtype=np.float64)
        good = np.isfinite(columns) & np.isfinite(rows) & np.isfinite(weights) & (weights >= 0)
        order = np.argsort(columns[good], kind="stable")
        cu, cv, cw = columns[good][order], rows[good][order], weights[good][order]
        grid = np.arange(int(width), dtype=np.float64)
        self.width = int(width)
        self.rows = np.full(self.width, np.nan)
        self.weights = np.zeros(self.width)
        self.n_points = int(cu.size)
        if cu.size >= 2:
            right = np.clip(np.searchsorted(cu, grid, side="left"), 1, cu.size - 1)
            left = right - 1
            span = cu[right] - cu[left]
            inside = (grid >= cu[0]) & (grid <= cu[-1]) & (span <= max_gap_px)
            self.rows[inside] = np.interp(grid[inside], cu, cv)
            self.weights[inside] = np.interp(grid[inside], cu, cw)
        elif cu.size == 1 and 0 <= round(cu[0]) < self.width:
            self.rows[int(round(cu[0]))] = cv[0]
            self.weights[int(round(cu[0]))] = cw[0]
        # Slope of each segment [i, i+1] for the refinement's Jacobian.
        self.slopes = np.append(np.diff(self.rows), np.nan)

    def lookup(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rows, weights and slopes (drow/dcol) at float columns ``u`` (any shape); NaN rows
        where ``u`` is off the table or between empty columns."""
        u = np.asarray(u, dtype=np.float64)
        finite = np.isfinite(u) & (u >= 0.0) & (u <= self.width - 1)
        uu = np.where(finite, u, 0.0)
        i = np.minimum(uu.astype(np.intp), self.width - 2) if self.width > 1 else np.zeros_like(uu, np.intp)
        t = uu - i
        r0 = self.rows[i]
        r1 = self.rows[np.minimum(i + 1, self.width - 1)]
        rows = r0 + t * (r1 - r0)
        rows = np.where(finite, rows, np.nan)
        weights = np.where(finite, self.weights[i] * (1 - t) + self.weights[np.minimum(i + 1, self.width - 1)] * t, 0.0)
        slopes = np.where(finite, self.slopes[i], np.nan)
        return rows, weights, slopes


@dataclass(frozen=True)
class PreparedElements:
    """Skyline element directions sorted by azimuth, in the thesis frame, ready for windows.

    Attributes: ``w`` (n, 3) unit directions (east, down, north); ``azimuth_rad`` (n,)
    sorted true azimuths; ``elevation_rad`` (n,); ``is_sea_horizon`` (n,) bool;
    ``ground_distance_m`` (n,); ``order`` (n,): each one's index in the elements it came from.
    """

    w: np.ndarray
    azimuth_rad: np.ndarray
    elevation_rad: np.ndarray
    is_sea_horizon: np.ndarray
    ground_distance_m: np.ndarray
    order: np.ndarray  # index into the elements each prepared one came from

    @classmethod
    def from_elements(cls, elements) -> "PreparedElements":
        directions = np.asarray(elements.directions_ned(), dtype=np.float64)
        azimuth = np.mod(np.arctan2(directions[:, 1], directions[:, 0]), 2 * math.pi)
        order = np.argsort(azimuth, kind="stable")
        elevation = -np.arcsin(np.clip(directions[:, 2], -1.0, 1.0))
        n = len(azimuth)
        sea = np.asarray(getattr(elements, "is_sea_horizon", np.zeros(n, bool)), bool)
        distance = np.asarray(getattr(elements, "ground_distance_m", np.full(n, np.inf)), np.float64)
        return cls(np.ascontiguousarray(w_from_ned(directions[order])), azimuth[order], elevation[order],
                   sea[order], distance[order], order)

    def every(self, stride: int) -> "PreparedElements":
        """Every ``stride``-th element (a sparser skyline for the 1-degree global stage)."""
        if stride <= 1:
            return self
        return PreparedElements(np.ascontiguousarray(self.w[::stride]), self.azimuth_rad[::stride],
                                self.elevation_rad[::stride], self.is_sea_horizon[::stride],
                                self.ground_distance_m[::stride], self.order[::stride])

    @property
    def n(self) -> int:
        return int(self.azimuth_rad.size)

    def window_spans(self, yaw_rad: np.ndarray, half_width_rad: float) -> tuple[np.ndarray, np.ndarray]:
        """First index and count (K,) of the circular run of elements within
        ``half_width_rad`` of each candidate yaw."""
        yaw = np.mod(np.asarray(yaw_rad, dtype=np.float64), 2 * math.pi)
        n = self.n
        if half_width_rad >= math.pi:
            return np.zeros(yaw.size, np.int64), np.full(yaw.size, n, np.int64)
        az2 = np.concatenate([self.azimuth_rad, self.azimuth_rad + 2 * math.pi])
        low = np.mod(yaw - half_width_rad, 2 * math.pi)
        start = np.searchsorted(az2, low, side="left")
        stop = np.searchsorted(az2, low + 2 * half_width_rad, side="right")
        return (start % max(n, 1)).astype(np.int64), np.minimum(stop - start, n).astype(np.int64)

    def windows(self, yaw_rad: np.ndarray, half_width_rad: float) -> tuple[np.ndarray, np.ndarray]:
        """Indices (K, W) of the elements within ``half_width_rad`` of each candidate yaw,
        and a mask (K, W) of which entries are real (rows are padded to the same W)."""
        yaw = np.mod(np.asarray(yaw_rad, dtype=np.float64), 2 * math.pi)
        n = self.n
        if half_width_rad >= math.pi or n == 0:
            idx = np.broadcast_to(np.arange(n), (yaw.size, n))
            return idx, np.ones(idx.shape, bool)
        az2 = np.concatenate([self.azimuth_rad, self.azimuth_rad + 2 * math.pi])
        low = np.mod(yaw - half_width_rad, 2 * math.pi)
        start = np.searchsorted(az2, low, side="left")
        stop = np.searchsorted(az2, low + 2 * half_width_rad, side="right")
        count = stop - start
        width = max(int(count.max()), 1)
        idx = (start[:, None] + np.arange(width)[None, :]) % n
        mask = np.arange(width)[None, :] < count[:, None]
        return idx, mask


# Directions this close to the camera's image plane are behind it (unit vectors).
_Z_MIN = 1e-6


def lens_for_search(intrinsics: Intrinsics, distortion: Distortion) -> np.ndarray:
    """The lens array of the search: trusted out to :func:`trusted_r2`."""
    return lens_array(intrinsics, distortion, trusted_r2(intrinsics, distortion))


def project_w(
    w: np.ndarray,
    yaw: np.ndarray,
    pitch: np.ndarray,
    roll: np.ndarray,
    intrinsics: Intrinsics,
    distortion: Distortion,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Project thesis-frame directions ``w`` (K, W, 3) with K attitudes (radians, (K,)) to
    distorted pixels (eqs. 3.2, 3.7). Returns u, v (K, W) and ``front`` (K, W): in front of
    the camera and within the lens model's valid field (elsewhere u, v are NaN)."""
    w = np.ascontiguousarray(w, dtype=np.float64)
    u = np.empty(w.shape[:2])
    v = np.empty(w.shape[:2])
    project_w_kernel(w, np.asarray(yaw, dtype=np.float64).ravel(), np.asarray(pitch, dtype=np.float64).ravel(),
                     np.asarray(roll, dtype=np.float64).ravel(), lens_for_search(intrinsics, distortion), _Z_MIN,
                     u, v)
    return u, v, np.isfinite(u)


def masked_median(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Median of each row of ``values`` (K, W) over ``mask``; NaN for empty rows."""
    filled = np.where(mask, values, np.inf)
    filled.sort(axis=1)
    n = mask.sum(axis=1)
    lo = np.clip((n - 1) // 2, 0, None)
    hi = np.clip(n // 2, 0, None)
    rows = np.arange(values.shape[0])
    with np.errstate(invalid="ignore"):
        out = 0.5 * (filled[rows, np.minimum(lo, values.shape[1] - 1)]
                     + filled[rows, np.minimum(hi, values.shape[1] - 1)])
    return np.where(n > 0, out, np.nan)


@dataclass
class Candidates:
    """A batch of K candidate attitudes (radians) and their last evaluation."""

    yaw: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray
    cost: np.ndarray | None = None
    n_points: np.ndarray | None = None


@njit(cache=True, inline="always")
def _project_one(w, e, m, lens):
    """Pixel of element ``e`` of ``w`` (n, 3) seen with ``camera_from_w`` = ``m``."""
    wx, wy, wz = w[e, 0], w[e, 1], w[e, 2]
    return camera_to_pixel(m[0, 0] * wx + m[0, 1] * wy + m[0, 2] * wz, m[1, 0] * wx + m[1, 1] * wy + m[1, 2] * wz,
                           m[2, 0] * wx + m[2, 1] * wy + m[2, 2] * wz, lens, _Z_MIN)


@njit(cache=True, inline="always")
def _lookup_one(table, u):
    width = table.size
    if not (u >= 0.0 and u <= width - 1):
        return np.nan
    i = min(int(u), width - 2)
    t = u - i
    return table[i] + t * (table[i + 1] - table[i])


@njit(cache=True)
def _evaluate_kernel(w, start, count, yaw, pitch, roll, table, lens, width, height,
                     clip, min_points, n_iterations, max_step, out_pitch, out_roll, out_cost, out_n):
    n_el = w.shape[0]
    k_max = yaw.size
    wmax = 1
    for k in range(k_max):
        wmax = max(wmax, count[k])
    us = np.empty(wmax)
    vs = np.empty(wmax)
    ds = np.empty(wmax)
    scratch = np.empty(wmax)
    scratch2 = np.empty(wmax)
    m_w = np.empty((3, 3))
    fy = lens[1]
    for k in range(k_max):
        p, r = pitch[k], roll[k]
        m = 0
        counted = 0
        total = 0.0
        for it in range(n_iterations + 1):
            camera_from_w_into(yaw[k], p, r, m_w)
            m = 0
            counted = 0
            total = 0.0
            for j in range(count[k]):
                e = (start[k] + j) % n_el
                u, v = _project_one(w, e, m_w, lens)
                if not (u >= 0.0 and u <= width - 1):
                    continue
                d = _lookup_one(table, u)
                syn_in = v >= -0.5 and v <= height - 0.5
                if d == d:
                    us[m] = u
                    vs[m] = v
                    ds[m] = d
                    m += 1
                    counted += 1
                    total += min(abs(d - v), clip)
                elif syn_in:
                    counted += 1
                    total += clip
            if it == n_iterations or m < 3:
                break
            # pitch, eq. 3.10 (median residual instead of the mean: detection outliers)
            for j in range(m):
                scratch[j] = ds[j] - vs[j]
            shift = np.median(scratch[:m])
            # roll, eq. 3.11: median angle of each skyline's points about its mean point
            mu_u = 0.0
            mu_d = 0.0
            mu_s = 0.0
            for j in range(m):
                mu_u += us[j]
                mu_d += ds[j]
                mu_s += vs[j]
            mu_u /= m
            mu_d /= m
            mu_s /= m
            for j in range(m):
                du = us[j] - mu_u
                if abs(du) < 1e-9:
                    du = 1e-9
                scratch[j] = math.atan((vs[j] - mu_s) / du)
                scratch2[j] = math.atan((ds[j] - mu_d) / du)
            turn = np.median(scratch[:m]) - np.median(scratch2[:m])
            # Bounded steps: a skyline matched to the wrong terrain must not spin the camera.
            p = min(max(p + max(-max_step, min(max_step, math.atan(shift / fy))), -1.5), 1.5)
            r = r + max(-max_step, min(max_step, turn))
        out_pitch[k] = p
        out_roll[k] = r
        out_n[k] = m
        if m >= min_points and counted > 0:
            out_cost[k] = total / counted
        else:
            out_cost[k] = np.inf


@njit(cache=True)
def _residual_jacobian_kernel(w, angles, free, table, lens, h, out_r, out_j, out_good):
    m = w.shape[0]
    n_free = 0
    for a in range(3):
        if free[a]:
            n_free += 1
    base_y, base_p, base_r = angles[0], angles[1], angles[2]
    matrices = np.empty((1 + n_free, 3, 3))
    col = 0
    for k in range(1 + n_free):
        y, p, r = base_y, base_p, base_r
        if k > 0:
            while not free[col]:
                col += 1
            if col == 0:
                y += h
            elif col == 1:
                p += h
            else:
                r += h
            col += 1
        camera_from_w_into(y, p, r, matrices[k])
    width = table.size
    for i in range(m):
        u0, v0 = _project_one(w, i, matrices[0], lens)
        d = _lookup_one(table, u0)
        if not (d == d) or not (u0 >= 0.0 and u0 <= width - 1):
            out_good[i] = False
            out_r[i] = 0.0
            for k in range(n_free):
                out_j[i, k] = 0.0
            continue
        j0 = min(int(u0), width - 2)
        slope = table[j0 + 1] - table[j0]
        if not (slope == slope):
            slope = 0.0
        out_good[i] = True
        out_r[i] = d - v0
        for k in range(n_free):
            u1, v1 = _project_one(w, i, matrices[k + 1], lens)
            if u1 == u1:
                out_j[i, k] = (slope * (u1 - u0) - (v1 - v0)) / h
            else:
                out_j[i, k] = 0.0


def residual_jacobian(w: np.ndarray, angles: np.ndarray, free: np.ndarray, table: SkylineTable,
                      intrinsics: Intrinsics, distortion: Distortion, h: float = 1e-7,
                      r2_max: float | None = None):
    """Residuals r (M,) = v_detected(u) - v of directions ``w`` (M, 3) at ``angles`` (yaw,
    pitch, roll; radians), their Jacobian (M, n_free) by forward differences of the
    projection (the detected skyline's slope taken per segment), and which are valid."""
    m = w.shape[0]
    n_free = int(np.count_nonzero(free))
    r, j, good = np.empty(m), np.empty((m, n_free)), np.empty(m, dtype=np.bool_)
    lens = lens_for_search(intrinsics, distortion)
    if r2_max is not None:
        lens[10] = r2_max
    _residual_jacobian_kernel(np.ascontiguousarray(w), np.asarray(angles, np.float64),
                              np.asarray(free, np.bool_), table.rows, lens, h, r, j, good)
    return r, j, good


def evaluate(
    prepared: "PreparedElements",
    cand: Candidates,
    half_width_rad: float,
    table: SkylineTable,
    intrinsics: Intrinsics,
    distortion: Distortion,
    clip_px: float,
    min_points: int,
    n_iterations: int,
) -> Candidates:
    """Update every candidate's pitch and roll ``n_iterations`` times (eqs. 3.9-3.11, yaw
    held), then score it with the clipped e_skyline.

    Pitch moves by the median residual times the pixel angle (eq. 3.10; the median instead
    of the mean keeps detection outliers out). Roll moves by the difference of the median
    angles of the synthetic and the detected skyline about their means (eq. 3.11).

    The cost is the mean over every element whose column falls inside the image of
    ``min(|v_detected - v|, clip_px)``, and ``clip_px`` where the synthetic point is in the
    image but the detector found no skyline in that column: a candidate cannot look good
    by matching only a few columns. Fewer than ``min_points`` matches cost ``inf``.
    """
    yaw = np.ascontiguousarray(cand.yaw, dtype=np.float64)
    start, count = prepared.window_spans(yaw, half_width_rad)
    k = yaw.size
    out_pitch, out_roll, out_cost = np.empty(k), np.empty(k), np.empty(k)
    out_n = np.empty(k, dtype=np.int64)
    _evaluate_kernel(prepared.w, start, count, yaw,
                     np.ascontiguousarray(cand.pitch, dtype=np.float64),
                     np.ascontiguousarray(cand.roll, dtype=np.float64), table.rows,
                     lens_for_search(intrinsics, distortion), float(intrinsics.width), float(intrinsics.height),
                     float(clip_px), int(min_points), int(n_iterations), _MAX_STEP_RAD, out_pitch, out_roll,
                     out_cost, out_n)
    return Candidates(yaw.copy(), out_pitch, out_roll, out_cost, out_n)
