"""The vectorised core of the skyline attitude estimator (thesis 3.2.3-3.2.4).

Everything here works on batches of candidate attitudes at once: ``K`` candidates, each
seeing a window of ``W`` skyline elements, so one numpy pass projects ``K x W`` element
directions, compares them with the detected skyline and updates every candidate's roll
and pitch (eqs. 3.9-3.11). :mod:`seacam.attitude.estimator.estimate` builds the coarse-to-fine
yaw search and the least-squares refinement on top of it.

Frames: the thesis's world frame ``w`` (x east, y down, z north) coincides with the camera
frame at zero attitude, so ``ned_from_camera = N0 Ry(yaw) Rx(pitch) Rz(roll)`` (eq. 3.7,
``N0`` = ``NED_FROM_ZERO_CAMERA``) and a camera-frame direction is
``Rz(roll)^T Rx(pitch)^T Ry(yaw)^T w``, written out below as sines and cosines so that
a whole grid of angles is a handful of array operations.

The residual of one element is ``v_detected(u) - v``: the detected skyline's row,
linearly interpolated at the synthetic point's column ``u``, minus the synthetic row
``v``. It is positive when the synthetic skyline lies above the detected one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

from seacam.geometry.intrinsics import Distortion, Intrinsics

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


def w_from_ned(directions_ned: np.ndarray) -> np.ndarray:
    """NED vectors (..., 3) -> thesis world frame (east, down, north)."""
    d = np.asarray(directions_ned, dtype=np.float64)
    return np.stack([d[..., 1], d[..., 2], d[..., 0]], axis=-1)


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
    yaw = np.asarray(yaw, dtype=np.float64)[:, None]
    pitch = np.asarray(pitch, dtype=np.float64)[:, None]
    roll = np.asarray(roll, dtype=np.float64)[:, None]
    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    cy_, sy_ = np.cos(yaw), np.sin(yaw)
    ax = cy_ * wx - sy_ * wz
    az = sy_ * wx + cy_ * wz
    cp, sp = np.cos(pitch), np.sin(pitch)
    by = cp * wy + sp * az
    bz = cp * az - sp * wy
    front = bz > 1e-6
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(front, 1.0 / bz, np.nan)
    xb, yb = ax * inv, by * inv
    cr, sr = np.cos(roll), np.sin(roll)
    x = cr * xb + sr * yb
    y = cr * yb - sr * xb
    if not distortion.is_zero:
        k1, k2, p1, p2, k3 = distortion.coefficients
        r2 = x * x + y * y
        # A polynomial lens model folds back far outside the field it was fitted on.
        front &= r2 < valid_r2(intrinsics, distortion)
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        x, y = (x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)
    u = intrinsics.fx * x + intrinsics.skew * y + intrinsics.cx
    v = intrinsics.fy * y + intrinsics.cy
    return u, v, front


def _field_r2(intrinsics: Intrinsics) -> float:
    """Squared normalised radius of the image's farthest corner."""
    x = max(intrinsics.cx + 0.5, intrinsics.width - 0.5 - intrinsics.cx) / intrinsics.fx
    y = max(intrinsics.cy + 0.5, intrinsics.height - 0.5 - intrinsics.cy) / intrinsics.fy
    return x * x + y * y


@lru_cache(maxsize=64)
def valid_r2(intrinsics: Intrinsics, distortion: Distortion) -> float:
    """Largest squared normalised radius the lens model is trusted at: twice the corner's
    radius, and never past the fold of the radial polynomial (``Distortion.max_radius``:
    beyond it far-off directions would fold back into the image)."""
    return float(min(4.0 * _field_r2(intrinsics), distortion.max_radius**2))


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
def _project_one(wx, wy, wz, cyaw, syaw, cp, sp, cr, sr, fx, fy, cx, cy, skew, dist, has_dist, r2_max):
    ax = cyaw * wx - syaw * wz
    az = syaw * wx + cyaw * wz
    by = cp * wy + sp * az
    bz = cp * az - sp * wy
    if bz <= 1e-6:
        return np.nan, np.nan
    xb = ax / bz
    yb = by / bz
    x = cr * xb + sr * yb
    y = cr * yb - sr * xb
    if has_dist:
        r2 = x * x + y * y
        if r2 >= r2_max:
            return np.nan, np.nan
        radial = 1.0 + r2 * (dist[0] + r2 * (dist[1] + r2 * dist[4]))
        xd = x * radial + 2.0 * dist[2] * x * y + dist[3] * (r2 + 2.0 * x * x)
        y = y * radial + dist[2] * (r2 + 2.0 * y * y) + 2.0 * dist[3] * x * y
        x = xd
    return fx * x + skew * y + cx, fy * y + cy


@njit(cache=True, inline="always")
def _lookup_one(table, u):
    width = table.size
    if not (u >= 0.0 and u <= width - 1):
        return np.nan
    i = min(int(u), width - 2)
    t = u - i
    return table[i] + t * (table[i + 1] - table[i])


@njit(cache=True)
def _evaluate_kernel(w, start, count, yaw, pitch, roll, table, fx, fy, cx, cy, skew, width, height,
                     dist, has_dist, r2_max, clip, min_points, n_iterations, max_step,
                     out_pitch, out_roll, out_cost, out_n):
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
    for k in range(k_max):
        cyaw, syaw = math.cos(yaw[k]), math.sin(yaw[k])
        p, r = pitch[k], roll[k]
        m = 0
        counted = 0
        total = 0.0
        for it in range(n_iterations + 1):
            cp, sp, cr, sr = math.cos(p), math.sin(p), math.cos(r), math.sin(r)
            m = 0
            counted = 0
            total = 0.0
            for j in range(count[k]):
                e = (start[k] + j) % n_el
                u, v = _project_one(w[e, 0], w[e, 1], w[e, 2], cyaw, syaw, cp, sp, cr, sr,
                                    fx, fy, cx, cy, skew, dist, has_dist, r2_max)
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
def _residual_jacobian_kernel(w, angles, free, table, fx, fy, cx, cy, skew, dist, has_dist, r2_max, h,
                              out_r, out_j, out_good):
    m = w.shape[0]
    n_free = 0
    for a in range(3):
        if free[a]:
            n_free += 1
    base_y, base_p, base_r = angles[0], angles[1], angles[2]
    trig = np.empty((1 + n_free, 8))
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
        trig[k, 0], trig[k, 1] = math.cos(y), math.sin(y)
        trig[k, 2], trig[k, 3] = math.cos(p), math.sin(p)
        trig[k, 4], trig[k, 5] = math.cos(r), math.sin(r)
    width = table.size
    for i in range(m):
        u0, v0 = _project_one(w[i, 0], w[i, 1], w[i, 2], trig[0, 0], trig[0, 1], trig[0, 2], trig[0, 3],
                              trig[0, 4], trig[0, 5], fx, fy, cx, cy, skew, dist, has_dist, r2_max)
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
            u1, v1 = _project_one(w[i, 0], w[i, 1], w[i, 2], trig[k + 1, 0], trig[k + 1, 1], trig[k + 1, 2],
                                  trig[k + 1, 3], trig[k + 1, 4], trig[k + 1, 5], fx, fy, cx, cy, skew, dist,
                                  has_dist, r2_max)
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
    _residual_jacobian_kernel(np.ascontiguousarray(w), np.asarray(angles, np.float64),
                              np.asarray(free, np.bool_), table.rows, intrinsics.fx, intrinsics.fy,
                              intrinsics.cx, intrinsics.cy, intrinsics.skew, distortion.coefficients,
                              not distortion.is_zero,
                              valid_r2(intrinsics, distortion) if r2_max is None else r2_max, h, r, j, good)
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
                     intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy, intrinsics.skew,
                     float(intrinsics.width), float(intrinsics.height), distortion.coefficients,
                     not distortion.is_zero, valid_r2(intrinsics, distortion), float(clip_px),
                     int(min_points), int(n_iterations), _MAX_STEP_RAD, out_pitch, out_roll, out_cost, out_n)
    return Candidates(yaw.copy(), out_pitch, out_roll, out_cost, out_n)
