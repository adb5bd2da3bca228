"""Camera attitude from points with known positions (resection, Wahba's problem).

Given a known camera position and world points with their observed pixels, find the
attitude (optionally also the focal length and k1) that minimises the reprojection
error, by robust least squares. A closed-form start comes from aligning the pixels' rays
with the directions to the points (Wahba's problem, SVD via scipy's ``align_vectors``),
so no initial attitude is needed; with an initial attitude (e.g. from an IMU) and only two
objects of known position, the same solver is the attitude correction of thesis 5.2.5.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from seacam.errors import BadInputError
from seacam.geometry.camera import Camera
from seacam.geometry.earth import refract_ned
from seacam.geometry.intrinsics import Distortion
from seacam.validate import points_array

__all__ = ["ResectionResult", "resect", "FITTABLE"]

FITTABLE = ("focal", "k1")


@dataclass(frozen=True)
class ResectionResult:
    """The fitted camera and how well it explains the points.

    ``residuals_px`` (N, 2) is observed minus projected pixel; ``inlier`` (N,) marks points
    whose residual after the robust fit was within 3 robust scales; the final fit uses
    the inliers only.
    """

    camera: Camera
    residuals_px: np.ndarray
    rmse_px: float
    inlier: np.ndarray
    fitted: dict
    converged: bool

    @property
    def attitude_deg(self) -> tuple[float, float, float]:
        return self.camera.attitude_deg


# Smallest ratio of the GCP rays' singular values (a measure of how far they are from all
# lying on one line of sight, or in one plane) and largest condition number of the fit's
# scaled Jacobian that still determine the unknowns in double precision.
_MIN_SPREAD = 1e-9
_MAX_CONDITION = 1e8


def _check_pixels(pixels: np.ndarray, intrinsics) -> None:
    """Refuse GCP pixels far outside the image (more than an image's size beyond it)."""
    for column, name, size in ((0, "u_px", intrinsics.width), (1, "v_px", intrinsics.height)):
        values = pixels[:, column]
        bad = (values < -size) | (values > 2 * size)
        if bad.any():
            raise BadInputError(name, f"{values[bad][0]!r} is far outside the {intrinsics.width} x "
                                f"{intrinsics.height} px image")


def _check_configuration(directions_ned: np.ndarray) -> None:
    """Refuse GCPs whose lines of sight (camera -> point, true geometry) cannot fix an
    attitude: all on one line of sight (identical points), or, with three or more, all in
    one plane through the camera (collinear points), by the singular values of the unit
    rays."""
    with np.errstate(invalid="ignore", divide="ignore"):
        rays = directions_ned / np.linalg.norm(directions_ned, axis=1, keepdims=True)
    if not np.isfinite(rays).all():
        raise BadInputError("gcps", "a ground control point lies at the camera's position")
    spread = np.linalg.svd(rays, compute_uv=False)
    if spread[1] < _MIN_SPREAD * spread[0]:
        raise BadInputError("gcps", f"all {len(rays)} ground control points lie on one line of sight "
                            "(identical points?): they cannot fix the attitude")
    if len(rays) >= 3 and spread[2] < _MIN_SPREAD * spread[0]:
        raise BadInputError("gcps", f"the {len(rays)} ground control points lie on one line with the camera's "
                            "lines of sight in one plane: give at least 3 points not on one line")


def _check_conditioning(jacobian: np.ndarray, fit: tuple[str, ...]) -> None:
    """Refuse a fit whose unknowns the GCPs do not determine: the condition number of the
    Jacobian at the solution, columns scaled to unit length, above 1e8."""
    jac = np.asarray(jacobian, dtype=np.float64)
    norms = np.linalg.norm(jac, axis=0)
    if not (np.isfinite(jac).all() and (norms > 0).all()):
        condition = np.inf
    else:
        values = np.linalg.svd(jac / norms, compute_uv=False)
        condition = values[0] / values[-1] if values[-1] > 0 else np.inf
    if not condition <= _MAX_CONDITION:
        unknowns = ", ".join(("attitude", *fit))
        raise BadInputError("gcps", f"the ground control points do not determine the {unknowns} "
                            f"(degenerate configuration: condition number {condition:.3g})")


def _initial_attitude(camera: Camera, directions_ned: np.ndarray, pixels: np.ndarray) -> Rotation:
    normalized = camera.distortion.undistort(pixels, camera.intrinsics)
    rays_camera = np.column_stack([normalized, np.ones(len(normalized))])
    rays_camera /= np.linalg.norm(rays_camera, axis=1, keepdims=True)
    unit_world = directions_ned / np.linalg.norm(directions_ned, axis=1, keepdims=True)
    rotation, _ = Rotation.align_vectors(unit_world, rays_camera)
    return rotation


def resect(
    camera: Camera,
    points_ned: np.ndarray,
    pixels: np.ndarray,
    fit: tuple[str, ...] = (),
    use_initial_attitude: bool = False,
    robust_scale_px: float = 2.0,
) -> ResectionResult:
    """Fit the attitude of ``camera`` (its position is kept) to points and their pixels.

    Parameters
    ----------
    camera : Camera
        Position, intrinsics and distortion to start from; its attitude is the starting
        guess only if ``use_initial_attitude``.
    points_ned : (N, 3) float
        World positions in the camera's local NED frame, metres.
    pixels : (N, 2) float
        Their observed (distorted) pixels.
    fit : subset of ("focal", "k1")
        Also fit a common scale of fx and fy, and/or the first radial coefficient.
    robust_scale_px : float
        Residual scale of the soft-L1 loss: larger residuals count linearly, not squared.
    """
    points = points_array("points_ned", points_ned, 3)
    pixels = points_array("pixels", pixels, 2)
    if len(points) != len(pixels):
        raise BadInputError("pixels", f"need one pixel per point, got {len(pixels)} for {len(points)}")
    unknown = [name for name in fit if name not in FITTABLE]
    if unknown:
        raise BadInputError("fit", f"unknown parameter {unknown[0]!r} (choose from {', '.join(FITTABLE)})")
    n_unknowns = 3 + len(fit)
    minimum = 2 if not fit else int(np.ceil(n_unknowns / 2))
    if len(points) < minimum:
        raise BadInputError("points", f"need at least {minimum} points to fit {n_unknowns} unknowns, got {len(points)}")
    if not (np.isfinite(points).all() and np.isfinite(pixels).all()):
        raise BadInputError("points", "must be finite")
    _check_pixels(pixels, camera.intrinsics)

    apparent = refract_ned(points, camera.radius_m, camera.refraction)
    origin = refract_ned(camera.position_ned, camera.radius_m, camera.refraction)
    directions = apparent - origin
    _check_configuration(points - camera.position_ned)
    start = camera.ned_from_camera if use_initial_attitude else _initial_attitude(camera, directions, pixels)
    base_k = camera.intrinsics
    base_d = camera.distortion

    def unpack(params: np.ndarray) -> Camera:
        rotation = start * Rotation.from_rotvec(params[:3])
        spec = camera.spec
        index = 3
        intrinsics, distortion = base_k, base_d
        if "focal" in fit:
            scale = np.exp(params[index])
            intrinsics = replace(base_k, fx=base_k.fx * scale, fy=base_k.fy * scale)
            index += 1
        if "k1" in fit:
            distortion = Distortion(params[index], base_d.k2, base_d.p1, base_d.p2, base_d.k3)
        spec = replace(spec, intrinsics=intrinsics, distortion=distortion)
        return replace(camera, spec=spec, ned_from_camera=rotation)

    def residuals(params: np.ndarray) -> np.ndarray:
        projected = unpack(params).project_directions(directions)
        # a point swung behind the camera: a large, smooth penalty instead of NaN
        error = np.where(np.isfinite(projected), projected - pixels, 1e4)
        return error.ravel()

    x0 = np.zeros(n_unknowns)
    if "k1" in fit:
        x0[-1] = base_d.k1
    solution = least_squares(residuals, x0, loss="soft_l1", f_scale=robust_scale_px, x_scale="jac")
    error = pixels - unpack(solution.x).project_directions(directions)
    inlier = np.linalg.norm(error, axis=1) <= 3.0 * robust_scale_px
    if not inlier.all() and inlier.sum() >= minimum:
        # the robust loss still lets outliers pull a little: refit on the inliers alone
        keep = np.repeat(inlier, 2)
        solution = least_squares(lambda p: residuals(p)[keep], solution.x, x_scale="jac")
    _check_conditioning(solution.jac, fit)
    fitted_camera = unpack(solution.x)
    error = pixels - fitted_camera.project_directions(directions)
    norm = np.linalg.norm(error, axis=1)
    fitted: dict = {}
    if "focal" in fit:
        fitted["fx_px"] = fitted_camera.intrinsics.fx
        fitted["fy_px"] = fitted_camera.intrinsics.fy
    if "k1" in fit:
        fitted["k1"] = fitted_camera.distortion.k1
    return ResectionResult(
        camera=fitted_camera,
        residuals_px=error,
        rmse_px=float(np.sqrt(np.mean(norm**2))),
        inlier=inlier,
        fitted=fitted,
        converged=bool(solution.success),
    )


