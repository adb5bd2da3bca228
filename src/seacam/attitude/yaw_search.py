"""The vectorised core of the skyline attitude estimator (thesis 3.2.3-3.2.4).

Everything here works on batches of candidate attitudes at once: ``K`` candidates, each
seeing a window of ``W`` skyline elements, so one numpy pass projects ``K x W`` element
directions, compares them with the detected skyline and updates every candidate's roll
and pitch (eqs. 3.9-3.11). :mod:`seacam.attitude.estimate` builds the coarse-to-fine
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

import numpy as np

from seacam.geometry.intrinsics import Distortion, Intrinsics

__all__ = ["SkylineTable", "PreparedElements", "Candidates", "project_w", "evaluate"]


class SkylineTable:
    """A detected skyline as a dense per-column lookup: rows and weights at integer columns.

    Parameters
    ----------
    columns, rows : (M,) float
        Skyline points in pixels (column u, row v); need not be sorted or dense.
    weights : (M,) float
        Confidence per point (>= 0); points with weight 0 are ignored.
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
        good = np.isfinite(columns) & np.isfinite(rows) & np.isfinite(weights) & (weights > 0)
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
    sorted true azimuths; ``elevation_rad`` (n,); ``is_sea_horizon`` (n,) bool.
    """

    w: np.ndarray
    azimuth_rad: np.ndarray
    elevation_rad: np.ndarray
    is_sea_horizon: np.ndarray

    @classmethod
    def from_elements(cls, elements) -> "PreparedElements":
        directions = np.asarray(elements.directions_ned(), dtype=np.float64)
        azimuth = np.mod(np.arctan2(directions[:, 1], directions[:, 0]), 2 * math.pi)
        order = np.argsort(azimuth, kind="stable")
        elevation = -np.arcsin(np.clip(directions[:, 2], -1.0, 1.0))
        sea = np.asarray(getattr(elements, "is_sea_horizon", np.zeros(len(azimuth), bool)), bool)
        return cls(w_from_ned(directions[order]), azimuth[order], elevation[order], sea[order])

    @property
    def n(self) -> int:
        return int(self.azimuth_rad.size)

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
        front &= r2 < 4.0 * _field_r2(intrinsics)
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


def evaluate(
    w_window: np.ndarray,
    mask: np.ndarray,
    cand: Candidates,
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
    pitch, roll = cand.pitch.copy(), cand.roll.copy()
    pixel_y = 1.0 / intrinsics.fy
    for iteration in range(n_iterations + 1):
        u, v, front = project_w(w_window, cand.yaw, pitch, roll, intrinsics, distortion)
        cols = front & mask & (u >= 0.0) & (u <= intrinsics.width - 1)
        v_det, _, _ = table.lookup(np.where(cols, u, np.nan))
        have = cols & np.isfinite(v_det)
        residual = np.where(have, v_det - v, 0.0)
        n = have.sum(axis=1)
        if iteration == n_iterations:
            break
        update = n >= 3
        shift = masked_median(residual, have)
        pitch = np.where(update, pitch + np.arctan(np.nan_to_num(shift) * pixel_y), pitch)
        # Roll: angles of each point about its skyline's mean point (u-bar, v-bar).
        safe_n = np.maximum(n, 1)
        mu_u = np.where(have, u, 0.0).sum(axis=1) / safe_n
        mu_d = np.where(have, v_det, 0.0).sum(axis=1) / safe_n
        mu_s = np.where(have, v, 0.0).sum(axis=1) / safe_n
        du = np.where(have, u - mu_u[:, None], 1.0)
        du = np.where(np.abs(du) < 1e-9, 1e-9, du)
        a_det = np.arctan(np.where(have, v_det - mu_d[:, None], 0.0) / du)
        a_syn = np.arctan(np.where(have, v - mu_s[:, None], 0.0) / du)
        turn = masked_median(a_syn, have) - masked_median(a_det, have)
        roll = np.where(update, roll + np.nan_to_num(turn), roll)
    syn_in = cols & (v >= -0.5) & (v <= intrinsics.height - 0.5)
    per_point = np.where(have, np.minimum(np.abs(residual), clip_px), np.where(syn_in, clip_px, 0.0))
    counted = have | syn_in
    n_counted = counted.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cost = per_point.sum(axis=1) / n_counted
    cost = np.where((n >= min_points) & (n_counted > 0), cost, np.inf)
    return Candidates(cand.yaw.copy(), pitch, roll, cost, n)
