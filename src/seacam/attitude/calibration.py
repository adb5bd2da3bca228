"""Camera intrinsics and mount rotation from a pan-tilt sweep of skyline images (3.3.3).

The thesis adjusted K and the PTU-to-world rotation wRp (eq. 3.12) by hand until one
image's synthetic skyline met its detected one. Here the same unknowns are fitted by least
squares on every image's skyline residuals at once, from images whose rotations relative
to each other are known (a pan-tilt unit's pan and tilt readings):

    ned_from_camera_i = ned_from_ptu * ptu_from_camera(pan_i, tilt_i)          (eq. 3.12)

``ned_from_ptu`` is the camera's attitude when the PTU reads pan = tilt = 0 (reported as
``mount_yaw/pitch/roll_deg`` in the camera-attitude convention); ``ptu_from_camera`` pans
about the PTU's vertical axis, then tilts about the panned horizontal axis, positive pan
clockwise seen from above and positive tilt up, exactly as yaw and pitch.

Unknowns: the mount rotation (3), fx and fy, optionally the radial distortion k1 and the
principal point. The start comes from estimating each image's attitude on its own
(:mod:`seacam.attitude.estimator.estimate`, the first by a global yaw search) and averaging the
mount rotations they imply.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from seacam.attitude.estimator.estimate import AttitudeEstimator, AttitudeGuess, EstimateConfig
from seacam.errors import BadInputError
from seacam.geometry import Distortion, Intrinsics, camera_attitude, camera_attitude_deg
from seacam.geometry.orientation import NED_FROM_ZERO_CAMERA
from seacam.geometry.projection import LENS_SIZE, field_r2, project_camera_frame

__all__ = ["CalibrationConfig", "CalibrationResult", "ptu_from_camera", "calibrate_sweep"]


@dataclass(frozen=True)
class CalibrationConfig:
    """What to fit and how. ``fit_k1``: radial distortion k1; ``fit_principal_point``: cx,
    cy (nearly interchangeable with the mount's yaw and pitch over a small sweep, so off by
    default); ``robust_scale_px``: soft-L1 scale; ``max_rounds``: re-selections of the
    points that fall in the images."""

    fit_k1: bool = False
    fit_principal_point: bool = False
    robust_scale_px: float = 1.5
    max_rounds: int = 3


@dataclass(frozen=True)
class CalibrationResult:
    """Fitted intrinsics, distortion and mount, with the residuals they leave (px)."""

    intrinsics: Intrinsics
    distortion: Distortion
    ned_from_ptu: Rotation
    residual_px: float                # mean |residual| over all points
    rms_px: float
    per_image_residual_px: np.ndarray  # (n_images,) mean |residual|
    n_points: int
    initial_residual_px: float        # with the starting camera and mount

    @property
    def mount_deg(self) -> tuple[float, float, float]:
        """(yaw_deg, pitch_deg, roll_deg) of the camera at pan = tilt = 0 (table 3.3's wRp)."""
        return camera_attitude_deg(self.ned_from_ptu)

    def camera_toml(self, name: str, base_distortion: Distortion | None = None) -> str:
        """A camera TOML (DESIGN.md keys) with the calibrated intrinsics."""
        k, d = self.intrinsics, self.distortion
        yaw, pitch, roll = self.mount_deg
        lines = [
            "# Calibrated by seacam attitude calibrate (pan-tilt sweep, thesis 3.3.3):",
            f"# mount yaw {yaw:.4f} deg, pitch {pitch:.4f} deg, roll {roll:.4f} deg;",
            f"# mean residual {self.residual_px:.3f} px over {self.n_points} skyline points.",
            f"name = {_toml_string(name)}",
            f"width_px = {k.width}",
            f"height_px = {k.height}",
            f"fx_px = {k.fx:.6f}",
            f"fy_px = {k.fy:.6f}",
            f"cx_px = {k.cx:.6f}",
            f"cy_px = {k.cy:.6f}",
            f"skew = {k.skew:.6f}",
        ]
        for key in ("k1", "k2", "p1", "p2", "k3"):
            value = getattr(d, key)
            if value != 0.0:
                lines.append(f"{key} = {value:.8g}")
        return "\n".join(lines) + "\n"


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def ptu_from_camera(pan_deg: float, tilt_deg: float) -> Rotation:
    """The camera's rotation relative to its pan = tilt = 0 pose (camera axes)."""
    return NED_FROM_ZERO_CAMERA.inv() * camera_attitude(pan_deg, tilt_deg, 0.0)


def _project(directions_cam: np.ndarray, p: np.ndarray, r2_max: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Camera-frame directions (N, 3) -> distorted pixels with intrinsics p = (fx, fy, cx, cy,
    skew, k1, k2, p1, p2, k3); only within ``r2_max`` (squared normalised radius), where the
    lens polynomial does not fold back."""
    lens = np.empty(LENS_SIZE)
    lens[:10] = p
    lens[10] = r2_max
    pixels = project_camera_frame(directions_cam, lens)
    return pixels[:, 0], pixels[:, 1], np.isfinite(pixels[:, 0])


def calibrate_sweep(skylines, pan_deg, tilt_deg, elements, camera,
                    config: CalibrationConfig = CalibrationConfig(),
                    estimate_config: EstimateConfig = EstimateConfig()) -> CalibrationResult:
    """Fit intrinsics and mount rotation to a pan-tilt sweep (3.3.3, automated).

    Parameters
    ----------
    skylines : sequence of DetectedSkyline or (columns, rows[, confidence])
        One detected skyline per image, pixels.
    pan_deg, tilt_deg : (n,) float
        The PTU's readings per image, degrees (pan clockwise from above, tilt up).
    elements : SkylineElements
        Skyline elements from the camera's (fixed) position.
    camera : Camera
        The starting camera model (data-sheet intrinsics and distortion).

    Returns
    -------
    CalibrationResult
    """
    pan = np.asarray(pan_deg, dtype=np.float64).ravel()
    tilt = np.asarray(tilt_deg, dtype=np.float64).ravel()
    skylines = list(skylines)
    if not (len(skylines) == pan.size == tilt.size) or pan.size < 2:
        raise BadInputError("sweep", f"need >= 2 images with a pan and tilt each, got {len(skylines)} "
                            f"skylines, {pan.size} pans, {tilt.size} tilts")
    if not (np.isfinite(pan).all() and np.isfinite(tilt).all()):
        raise BadInputError("sweep", "pan_deg and tilt_deg must be finite")
    estimator = AttitudeEstimator(elements, camera, estimate_config)
    tables = [estimator.table(s) for s in skylines]
    relative = [ptu_from_camera(a, b) for a, b in zip(pan, tilt)]

    # Start: each image on its own, the first by a global search, the others predicted.
    first = estimator.estimate(skylines[0])
    if not first.yaw_observable:
        raise BadInputError("sweep", "the first image's yaw is not observable (flat skyline); "
                            "calibration needs terrain in view")
    mount0 = first.ned_from_camera * relative[0].inv()
    mounts = [mount0]
    for i in range(1, len(skylines)):
        yaw, pitch, roll = camera_attitude_deg(mount0 * relative[i])
        estimate = estimator.estimate(skylines[i], AttitudeGuess(roll, pitch, yaw))
        if estimate.yaw_observable:
            mounts.append(estimate.ned_from_camera * relative[i].inv())
    mount_start = Rotation.concatenate(mounts).mean()

    k, d = camera.intrinsics, camera.distortion
    base = np.array([k.fx, k.fy, k.cx, k.cy, k.skew, *d.coefficients], dtype=np.float64)
    directions = np.asarray(elements.directions_ned(), dtype=np.float64)
    relative_matrices = np.stack([r.as_matrix() for r in relative])  # ptu_from_camera
    r2_max = 2.0 * field_r2(k)

    def unpack(x):
        mount = Rotation.from_rotvec(x[:3]) * mount_start
        p = base.copy()
        p[0] = base[0] * math.exp(x[3])
        p[1] = base[1] * math.exp(x[4])
        i = 5
        if config.fit_k1:
            p[5] = x[i]
            i += 1
        if config.fit_principal_point:
            p[2], p[3] = base[2] + x[i], base[3] + x[i + 1]
        return mount, p

    def project_all(x, selection):
        """Pixels of the selected (image, element) pairs."""
        mount, p = unpack(x)
        camera_from_ned = np.einsum("nji,jk->nik", relative_matrices, mount.as_matrix().T)  # (R_i)^T M^T
        image_index, element_index = selection
        cam = np.einsum("nij,nj->ni", camera_from_ned[image_index], directions[element_index])
        return _project(cam, p, r2_max)

    def select(x):
        """Per image, the elements whose synthetic point lies in the image on a detected column."""
        mount, p = unpack(x)
        images, chosen = [], []
        every = np.arange(len(directions))
        for i, table in enumerate(tables):
            u, v, front = project_all(x, (np.full(len(directions), i), every))
            rows, _, _ = table.lookup(np.where(front, u, np.nan))
            keep = front & np.isfinite(rows) & (v >= -0.5) & (v <= k.height - 0.5)
            images.append(np.full(int(keep.sum()), i))
            chosen.append(every[keep])
        return np.concatenate(images), np.concatenate(chosen)

    def residuals(x, selection):
        u, v, front = project_all(x, selection)
        out = np.empty(u.size)
        for i, table in enumerate(tables):
            mine = selection[0] == i
            rows, _, _ = table.lookup(np.where(front[mine], u[mine], np.nan))
            out[mine] = rows - v[mine]
        return out

    n_params = 5 + int(config.fit_k1) + 2 * int(config.fit_principal_point)
    x = np.zeros(n_params)
    selection = select(x)
    if selection[0].size < 10:
        raise BadInputError("sweep", "the synthetic skylines do not meet the detected ones in any image")
    r0 = residuals(x, selection)
    initial = float(np.nanmean(np.abs(r0)))
    clip = max(5.0, 0.02 * k.height)
    scale = np.full(n_params, 1e-4)
    for _ in range(config.max_rounds):
        fun = lambda x, s=selection: np.nan_to_num(residuals(x, s), nan=clip)  # noqa: E731
        solution = least_squares(fun, x, loss="soft_l1", f_scale=config.robust_scale_px, x_scale=scale,
                                 method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
        moved = np.max(np.abs(solution.x - x))
        x = solution.x
        new_selection = select(x)
        same = (new_selection[0].size == selection[0].size
                and np.array_equal(new_selection[1], selection[1]))
        selection = new_selection
        if same or moved < 1e-9:
            break
    r = residuals(x, selection)
    good = np.isfinite(r)
    per_image = np.array([np.mean(np.abs(r[good & (selection[0] == i)])) if np.any(good & (selection[0] == i))
                          else np.nan for i in range(len(tables))])
    mount, p = unpack(x)
    intrinsics = replace(k, fx=float(p[0]), fy=float(p[1]), cx=float(p[2]), cy=float(p[3]))
    distortion = Distortion(*(float(c) for c in p[5:10]))
    return CalibrationResult(intrinsics, distortion, mount, float(np.mean(np.abs(r[good]))),
                             float(np.sqrt(np.mean(r[good] ** 2))), per_image, int(good.sum()), initial)

