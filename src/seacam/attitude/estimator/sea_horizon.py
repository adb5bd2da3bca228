"""Roll and pitch from a bare sea horizon, given the camera and its altitude.

The apparent sea horizon is the small circle of lines of sight dipping by the (refracted)
dip angle below the horizontal (thesis eqs. 4.3-4.4); seen through the camera it projects
to a curve that depends on roll and pitch, and on yaw not at all (the circle is the same
in every azimuth), so yaw is held fixed. Roll and pitch are fitted by least squares of the
projected horizon (:meth:`seacam.geometry.Camera.horizon_pixels`, interpolated at the
detected columns) against the detected rows, weighted by the detection's confidence.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares

from seacam.attitude.skyline.types import DetectedSkyline
from seacam.errors import BadInputError, NotObservableError
from seacam.geometry import Camera, camera_attitude

__all__ = ["sea_horizon_attitude", "predicted_horizon_rows", "horizon_band_rows"]

_HORIZON_POINTS = 7200  # 0.05 deg apart in azimuth: chords sag < 1e-3 px on a 45 mm lens


def predicted_horizon_rows(camera: Camera, columns: np.ndarray, n_points: int = _HORIZON_POINTS) -> np.ndarray:
    """Rows (M,) of the camera's apparent sea horizon at ``columns`` (M,); NaN where the
    horizon does not cross that column.

    The horizon's lines of sight (:meth:`Camera.horizon_directions_ned`) are projected
    through the lens, kept a little beyond the image's sides too (so columns at the very
    edge are bracketed), and interpolated linearly between neighbours.
    """
    columns = np.asarray(columns, dtype=np.float64)
    pixels = camera.project_directions(camera.horizon_directions_ned(n_points))
    width = camera.intrinsics.width
    margin = 0.05 * width
    keep = np.isfinite(pixels).all(axis=1) & (pixels[:, 0] > -margin) & (pixels[:, 0] < width - 1 + margin)
    pixels = pixels[keep]
    if pixels.shape[0] < 2:
        return np.full(columns.shape, np.nan)
    pixels = pixels[np.argsort(pixels[:, 0], kind="stable")]
    rows = np.interp(columns, pixels[:, 0], pixels[:, 1])
    outside = (columns < pixels[0, 0]) | (columns > pixels[-1, 0])
    return np.where(outside, np.nan, rows)


def sea_horizon_attitude(skyline: DetectedSkyline, camera: Camera, yaw_deg: float = 0.0,
                         max_iterations: int = 50) -> tuple[float, float, float]:
    """Camera roll and pitch from a sea horizon found in its image.

    Parameters
    ----------
    skyline : DetectedSkyline, the horizon's rows at columns of this camera's image
    camera : Camera, with the image's intrinsics, distortion, position (its altitude above
        the sea sets the dip) and refraction; its attitude is only a starting point
    yaw_deg : float, held fixed (a bare sea horizon does not determine it)

    Returns
    -------
    (roll_deg, pitch_deg, residual_px): the camera attitude (seacam convention: pitch of the
    optical axis positive up, roll positive when the image's right side goes down) and the
    confidence-weighted RMS distance of the detected rows from the fitted horizon, pixels.

    Raises
    ------
    BadInputError
        Fewer than 2 usable points.
    NotObservableError
        No roll and pitch put the horizon through the detected columns.
    """
    columns = np.asarray(skyline.columns, dtype=np.float64)
    rows = np.asarray(skyline.rows, dtype=np.float64)
    weight = np.asarray(skyline.confidence, dtype=np.float64)
    use = np.isfinite(columns) & np.isfinite(rows) & (weight > 0)
    if use.sum() < 2:
        raise BadInputError("skyline", f"needs at least 2 points with confidence > 0, got {int(use.sum())}")
    columns, rows, weight = columns[use], rows[use], weight[use]
    sqrt_w = np.sqrt(weight / weight.mean())
    intr = camera.intrinsics
    big = 10.0 * (intr.width + intr.height)

    def residual(angles_deg):
        turned = camera.with_attitude(camera_attitude(yaw_deg, angles_deg[1], angles_deg[0]))
        predicted = predicted_horizon_rows(turned, columns)
        r = predicted - rows
        # columns the horizon misses cost as much as being far off, smoothly in the guess
        return sqrt_w * np.where(np.isfinite(r), r, big)

    # a start from the line through the detection: slope gives roll, the centre row pitch
    centre_row = float(np.interp(intr.cx, columns, rows))
    slope = np.polyfit(columns - intr.cx, rows, 1)[0] if columns.size >= 2 else 0.0
    dip_deg = math.degrees(camera.horizon_dip_rad())
    pitch0 = -dip_deg - math.degrees(math.atan((intr.cy - centre_row) / intr.fy))
    starts = [np.array([sign * math.degrees(math.atan(slope)), pitch0]) for sign in (1.0, -1.0)]
    best = None
    for start in starts:
        cost = float(np.sum(residual(start) ** 2))
        if best is None or cost < best[0]:
            best = (cost, start)
    fit = least_squares(residual, best[1], x_scale=np.array([1.0, 1.0]), diff_step=1e-7,
                        max_nfev=max_iterations * 3, xtol=1e-12, ftol=1e-12)
    final = residual(fit.x) / sqrt_w
    if not np.all(np.abs(final) < big / 2):
        raise NotObservableError("no roll and pitch put the sea horizon through the detected columns")
    rms = float(np.sqrt(np.sum(weight * final ** 2) / np.sum(weight)))
    roll_deg = float((fit.x[0] + 180.0) % 360.0 - 180.0)
    return roll_deg, float(fit.x[1]), rms


def horizon_band_rows(camera: Camera, max_pitch_deg: float, max_roll_deg: float,
                      steps: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """Where the sea horizon can lie in each column (low, high rows, (W,) each) when the
    camera's pitch and roll are within +-``max_pitch_deg`` / ``max_roll_deg`` of its
    attitude (a gimbal's command, an IMU's reading): the prior of
    :func:`seacam.attitude.skyline.sea.sea_horizon`'s ``band``. The dip comes from the
    camera's altitude and refraction; the band is the envelope of the horizons of a
    ``steps`` x ``steps`` grid of attitudes over the limits (rows are monotonic in pitch,
    and roll tilts the line about the centre, so the grid's corners bound it). Columns the
    horizon leaves are unconstrained (NaN)."""
    from seacam.geometry import camera_attitude_deg
    from seacam.validate import in_range

    in_range("max_pitch_deg", max_pitch_deg, 0.0, 45.0)
    in_range("max_roll_deg", max_roll_deg, 0.0, 45.0)
    yaw, pitch, roll = camera_attitude_deg(camera.ned_from_camera)
    columns = np.arange(camera.intrinsics.width, dtype=np.float64)
    rows = []
    for dp in np.linspace(-max_pitch_deg, max_pitch_deg, steps):
        for dr in np.linspace(-max_roll_deg, max_roll_deg, steps):
            turned = camera.with_attitude(camera_attitude(yaw, float(np.clip(pitch + dp, -89.0, 89.0)), roll + dr))
            rows.append(predicted_horizon_rows(turned, columns))
    rows = np.array(rows)
    every = np.isfinite(rows).all(axis=0)
    low = np.where(every, np.nanmin(np.where(np.isfinite(rows), rows, np.inf), axis=0), np.nan)
    high = np.where(every, np.nanmax(np.where(np.isfinite(rows), rows, -np.inf), axis=0), np.nan)
    return low, high
