"""The camera and lens kernel: pinhole + OpenCV distortion and the curved, refracting sea,
compiled by numba. Every projection in seacam goes through these functions.

The lens is one float64 array (:func:`lens_array`): ``fx, fy, cx, cy, skew`` (K of eq. 3.3,
pixels), ``k1, k2, p1, p2, k3`` (OpenCV's order) and ``r2_max``, the squared normalised
radius beyond which the lens is not trusted (a point there is not imaged: NaN). Rotations
are built by scipy (:class:`Camera`) and passed in as 3 x 3 matrices; only the yaw search's
inner loop, which turns thousands of candidate attitudes, builds eq. 3.7's matrix here
(:func:`camera_from_w_into`, pinned to scipy by a test).

Scalar kernels (``@njit``, called from other kernels): :func:`distort`, :func:`undistort`,
:func:`camera_to_pixel`, :func:`pixel_to_normalized`. Array kernels (``*_kernel``) fill
preallocated outputs, in blocks of 256 points taken through short loops over columns
that LLVM vectorises (with AVX-512 where the CPU has it: :func:`_wide_vectors`). No
transcendental function and no branch in the common path: refraction maps a point
between two spheres with short series for the arc angle and the height, exact to
rounding for arcs up to 1/16 rad, 400 km; undistortion takes two chord steps from the
inverse series with that series' own Jacobian, then, for the pixels a strong lens leaves
unsettled, up to three Newton steps; longer arcs and pixels still unsettled are redone by
a scalar pass with libm and up to 100 Newton steps.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

__all__ = [
    "LENS_SIZE",
    "lens_array",
    "field_r2",
    "trusted_r2",
    "distort",
    "undistort",
    "camera_to_pixel",
    "pixel_to_normalized",
    "camera_from_w_into",
    "distort_kernel",
    "undistort_kernel",
    "project_kernel",
    "rays_kernel",
    "back_project_kernel",
    "project_w_kernel",
    "rescale_kernel",
    "project_camera_frame",
]

LENS_SIZE = 11
# Fused multiply-add only (one rounding instead of two: never less exact); no other
# fast-math licence (NaN, infinities, order of operations all kept).
_FMA = {"contract"}
_SERIES_LIMIT2 = 1.0 / 256.0  # (1/16 rad, 400 km)^2: the series below are exact to rounding inside it
_CONVERGED = 1e-14  # normalised units: 4e-11 px on a 4000 px focal length
_NEWTON_STEPS = 100
_POLISH_STEPS = 3  # vectorised Newton steps for the pixels the fixed chord steps leave unsettled
_BLOCK = 256  # points per block: the kernels' column buffers stay in L1


@intrinsic
def _wide_vectors(typingctx):
    """Let LLVM use the CPU's widest vectors (512 bits with AVX-512) in the function that
    calls this: LLVM prefers 256 bits on Intel's AVX-512 parts unless a function asks
    (its attribute ``prefer-vector-width``). The same operations on more lanes at once,
    the same results; no effect on a CPU without AVX-512."""
    def codegen(context, builder, signature, args):
        # llvmlite checks attribute names against a fixed list that lacks LLVM's
        # key="value" attributes; the set underneath writes it into the IR as given (and
        # should llvmlite change that, the kernels keep LLVM's default width)
        attributes = builder.function.attributes
        if isinstance(attributes, set):
            set.add(attributes, '"prefer-vector-width"="512"')
        return context.get_dummy_value()

    return types.void(), codegen


def lens_array(intrinsics, distortion, r2_max: float | None = None) -> np.ndarray:
    """The lens as the kernels take it, shape (11,): fx, fy, cx, cy, skew, k1, k2, p1, p2,
    k3, r2_max. ``r2_max`` defaults to the fold of the radial polynomial
    (``Distortion.max_radius`` squared; inf for a lens that never folds)."""
    limit = distortion.max_radius**2 if r2_max is None else r2_max
    k = intrinsics
    return np.array([k.fx, k.fy, k.cx, k.cy, k.skew, *distortion.coefficients, limit], dtype=np.float64)


def field_r2(intrinsics) -> float:
    """Squared normalised radius of the image's farthest corner (pinhole)."""
    x = max(intrinsics.cx + 0.5, intrinsics.width - 0.5 - intrinsics.cx) / intrinsics.fx
    y = max(intrinsics.cy + 0.5, intrinsics.height - 0.5 - intrinsics.cy) / intrinsics.fy
    return x * x + y * y


def trusted_r2(intrinsics, distortion) -> float:
    """Largest squared normalised radius a fitted lens polynomial is trusted at: twice the
    corner's radius, never past the fold (beyond it far-off directions would fold back
    into the image); inf for a pinhole, which has no fold."""
    if distortion.is_zero:
        return math.inf
    return float(min(4.0 * field_r2(intrinsics), distortion.max_radius**2))


# ----------------------------------------------------------------- scalar kernels
@njit(cache=True, error_model="numpy", fastmath=_FMA)
def distort(x, y, k1, k2, p1, p2, k3):
    """Ideal normalised (x, y) -> distorted normalised (OpenCV's Brown-Conrady model)."""
    r2 = x * x + y * y
    # x radial + 2 p1 x y + p2 (r2 + 2 x^2) and its y twin, with the shared factor
    # radial + 2 (p1 y + p2 x) taken out: fewer operations, the same polynomial
    common = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)) + 2.0 * (p1 * y + p2 * x)
    return x * common + p2 * r2, y * common + p1 * r2


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def _newton_step(x, y, xd, yd, k1, k2, p1, p2, k3):
    """One Newton step of distort(x, y) = (xd, yd); returns the new (x, y) and the residual
    (L1, normalised) at the old one."""
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    slope = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)  # d radial / d r2
    fx = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) - xd
    fy = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y - yd
    j11 = radial + 2.0 * x * x * slope + 2.0 * p1 * y + 6.0 * p2 * x
    j12 = 2.0 * x * y * slope + 2.0 * p1 * x + 2.0 * p2 * y
    j22 = radial + 2.0 * y * y * slope + 6.0 * p1 * y + 2.0 * p2 * x
    inv = 1.0 / (j11 * j22 - j12 * j12)
    return x - (j22 * fx - j12 * fy) * inv, y - (j11 * fy - j12 * fx) * inv, abs(fx) + abs(fy)


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def undistort(xd, yd, k1, k2, p1, p2, k3):
    """Distorted normalised (xd, yd) -> ideal, by Newton's method to convergence (at most
    100 steps); also returns the final residual (L1, normalised) so the caller can refuse
    a point no ray reaches."""
    x, y = xd, yd
    residual = math.inf
    for _ in range(_NEWTON_STEPS):
        nx, ny, residual = _newton_step(x, y, xd, yd, k1, k2, p1, p2, k3)
        if not residual > _CONVERGED:  # converged (or NaN): keep the evaluated point
            break
        x, y = nx, ny
    return x, y, residual


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def camera_to_pixel(X, Y, Z, lens, z_min):
    """A camera-frame direction (x right, y down, z forward) -> observed pixel (u, v), eq.
    3.2; NaN unless Z > z_min and the normalised radius is within ``lens[10]``."""
    if not Z > z_min:
        return np.nan, np.nan
    x = X / Z
    y = Y / Z
    if not x * x + y * y < lens[10]:
        return np.nan, np.nan
    xd, yd = distort(x, y, lens[5], lens[6], lens[7], lens[8], lens[9])
    return lens[0] * xd + lens[4] * yd + lens[2], lens[1] * yd + lens[3]


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def pixel_to_normalized(u, v, lens):
    """Observed pixel -> ideal normalised (x, y); NaN where no ray within ``lens[10]``
    distorts to within 1e-3 px of it (beyond the fold of a strong barrel lens)."""
    yd = (v - lens[3]) / lens[1]
    xd = (u - lens[2] - lens[4] * yd) / lens[0]
    x, y, residual = undistort(xd, yd, lens[5], lens[6], lens[7], lens[8], lens[9])
    if residual > _CONVERGED:
        ex, ey = distort(x, y, lens[5], lens[6], lens[7], lens[8], lens[9])
        du = lens[0] * (ex - xd) + lens[4] * (ey - yd)
        dv = lens[1] * (ey - yd)
        if not du * du + dv * dv < 1e-6:
            return np.nan, np.nan
    if not x * x + y * y < lens[10]:
        return np.nan, np.nan
    return x, y


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def camera_from_w_into(yaw, pitch, roll, out):
    """Write ``camera_from_w`` (3, 3) of a camera attitude (radians) into ``out``: the
    transpose of eq. 3.7's ``wRc = Ry(yaw) Rx(pitch) Rz(roll)`` in the thesis frame w."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    # rows of Rz(roll)^T Rx(pitch)^T Ry(yaw)^T
    out[0, 0] = cr * cy + sr * sp * sy
    out[0, 1] = sr * cp
    out[0, 2] = -cr * sy + sr * sp * cy
    out[1, 0] = -sr * cy + cr * sp * sy
    out[1, 1] = cr * cp
    out[1, 2] = sr * sy + cr * sp * cy
    out[2, 0] = cp * sy
    out[2, 1] = -sp
    out[2, 2] = cp * cy


# -------------------------------------------------- the sea's two spheres (refraction)
@njit(cache=True, error_model="numpy", fastmath=_FMA, inline="always")
def _atan_ratio(t2):
    """atan(t) / t from t^2 (Taylor, to t^12), exact to rounding for t <= 1/16."""
    return 1.0 + t2 * (-1.0 / 3.0 + t2 * (1.0 / 5.0 + t2 * (-1.0 / 7.0 + t2 * (
        1.0 / 9.0 + t2 * (-1.0 / 11.0 + t2 * (1.0 / 13.0))))))


@njit(cache=True, error_model="numpy", fastmath=_FMA, inline="always")
def _sin_cos_ratios(x2):
    """sin(x) / x and (1 - cos(x)) / x^2 from x^2 (Taylor, to x^8), exact to rounding for
    x <= 1/16."""
    sine = 1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362880.0))))
    cosine = 0.5 + x2 * (-1.0 / 24.0 + x2 * (1.0 / 720.0 + x2 * (-1.0 / 40320.0 + x2 * (1.0 / 3628800.0))))
    return sine, cosine


@njit(cache=True, error_model="numpy", fastmath=_FMA, inline="always")
def _sqrt_excess_ratio(t2):
    """(sqrt(1 + t^2) - 1) / t^2 from t^2 (binomial series, to t^14), exact to rounding
    for t <= 1/16: a point's height over a sphere without a square root."""
    return 1.0 / 2.0 + t2 * (-1.0 / 8.0 + t2 * (1.0 / 16.0 + t2 * (-5.0 / 128.0 + t2 * (7.0 / 256.0 + t2 * (
        -21.0 / 1024.0 + t2 * (33.0 / 2048.0 + t2 * (-429.0 / 32768.0)))))))


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def _rescale_block(bn, be, bd, size, r_from, r_to, on_sphere, ok, x2_, a_, height_, inv_):
    """Points (columns ``bn``, ``be``, ``bd``: NED over a sphere of radius ``r_from``
    centred at (0, 0, r_from)) -> in place, the points at the same arc distance, azimuth
    and height over a sphere of radius ``r_to``: refraction as the effective earth (see
    :mod:`seacam.geometry.earth`). Short series in the arc angle, no libm; ``ok`` is
    ANDed with where they are exact (arcs up to 1/16 rad, above the centre), elsewhere
    the caller uses :func:`_rescale_exact`. ``on_sphere``: the points lie on the sphere
    (height 0, known without a square root). Two short loops (the arc angle, then its sine
    and cosine) so that the processor overlaps many points' polynomial chains; ``x2_``,
    ``a_``, ``height_``, ``inv_`` are scratch columns."""
    _wide_vectors()
    for j in range(size):
        inv_[j] = 1.0 / (r_from - bd[j])
    _rescale_block_inv(bn, be, bd, inv_, size, r_from, r_to, on_sphere, ok, x2_, a_, height_)


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def _rescale_block_inv(bn, be, bd, inv_, size, r_from, r_to, on_sphere, ok, x2_, a_, height_):
    """:func:`_rescale_block` given ``inv_``, the column of 1 / (r_from - down) (the
    back-projection has it from the sphere intersection's division)."""
    _wide_vectors()
    ratio = r_from / r_to
    for j in range(size):
        n, e, d = bn[j], be[j], bd[j]
        h2 = n * n + e * e
        vertical = r_from - d
        inv = inv_[j]
        t2 = h2 * inv * inv  # tan^2 of the arc angle
        a = _atan_ratio(t2)
        x2 = ratio * ratio * t2 * a * a  # (the arc angle on the new sphere)^2
        x2_[j], a_[j] = x2, ratio * a * inv  # new arc angle / old horizontal distance
        # height = vertical sqrt(1 + t^2) - r_from = -d + (h2 / vertical) (sqrt(1 + t^2) - 1) / t^2
        height_[j] = 0.0 if on_sphere else h2 * inv * _sqrt_excess_ratio(t2) - d
        ok[j] = ok[j] & (not (t2 >= _SERIES_LIMIT2 or x2 >= _SERIES_LIMIT2 or vertical <= 0.0))
    for j in range(size):
        x2, height = x2_[j], height_[j]
        s, c = _sin_cos_ratios(x2)
        scale = (r_to + height) * s * a_[j]  # new horizontal distance / old one
        one_minus_cos = x2 * c
        bn[j], be[j] = bn[j] * scale, be[j] * scale
        bd[j] = r_to * one_minus_cos - height * (1.0 - one_minus_cos)


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def _rescale_exact(n, e, d, r_from, r_to):
    """One point of :func:`_rescale_block` for any arc, with libm."""
    horizontal = math.sqrt(n * n + e * e)
    vertical = r_from - d
    gamma = math.atan2(horizontal, vertical) * (r_from / r_to)
    arm = r_to + math.sqrt(horizontal * horizontal + vertical * vertical) - r_from
    new_horizontal = arm * math.sin(gamma)
    down = r_to - arm * math.cos(gamma)
    if horizontal > 0.0:
        return n * new_horizontal / horizontal, e * new_horizontal / horizontal, down
    return 0.0, 0.0, down


# ------------------------------------------------------------------ array kernels
@njit(cache=True, error_model="numpy", fastmath=_FMA)
def rescale_kernel(points, r_from, r_to, out):
    """Points (N, 3) NED over the sphere of ``r_from`` -> into ``out`` (N, 3), the points
    at the same arc distance, azimuth and height over the sphere of ``r_to``: refraction
    (true earth -> effective earth) and its inverse, the map every refraction in seacam
    uses (:func:`seacam.geometry.earth.refract_ned`). Returns how many points the scalar
    pass (libm) redid."""
    _wide_vectors()
    bn, be, bd = np.empty(_BLOCK), np.empty(_BLOCK), np.empty(_BLOCK)
    s1, s2, s3, s4 = np.empty(_BLOCK), np.empty(_BLOCK), np.empty(_BLOCK), np.empty(_BLOCK)
    fine = np.empty(_BLOCK, dtype=np.bool_)
    n_slow = 0
    n_points = points.shape[0]
    for start in range(0, n_points, _BLOCK):
        size = min(_BLOCK, n_points - start)
        for j in range(size):
            bn[j], be[j], bd[j], fine[j] = points[start + j, 0], points[start + j, 1], points[start + j, 2], True
        _rescale_block(bn, be, bd, size, r_from, r_to, False, fine, s1, s2, s3, s4)
        for j in range(size):
            i = start + j
            if fine[j]:
                out[i, 0], out[i, 1], out[i, 2] = bn[j], be[j], bd[j]
            else:
                n_slow += 1
                out[i, 0], out[i, 1], out[i, 2] = _rescale_exact(points[i, 0], points[i, 1], points[i, 2], r_from, r_to)
    return n_slow


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def distort_kernel(normalized, lens, out):
    """Ideal normalised (N, 2) -> observed pixels (N, 2) into ``out``; NaN beyond r2_max."""
    _wide_vectors()
    fx, fy, cx, cy, skew = lens[0], lens[1], lens[2], lens[3], lens[4]
    k1, k2, p1, p2, k3, r2_max = lens[5], lens[6], lens[7], lens[8], lens[9], lens[10]
    for i in range(normalized.shape[0]):
        x, y = normalized[i, 0], normalized[i, 1]
        xd, yd = distort(x, y, k1, k2, p1, p2, k3)
        keep = x * x + y * y < r2_max
        out[i, 0] = fx * xd + skew * yd + cx if keep else np.nan
        out[i, 1] = fy * yd + cy if keep else np.nan


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def undistort_kernel(pixels, lens, out):
    """Observed pixels (N, 2) -> ideal normalised (N, 2) into ``out``; NaN where no ray."""
    for i in range(pixels.shape[0]):
        out[i, 0], out[i, 1] = pixel_to_normalized(pixels[i, 0], pixels[i, 1], lens)


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def project_kernel(points, camera_from_ned, origin, radius_m, effective_radius_m, refract, lens, out):
    """World points (N, 3) NED -> observed pixels (N, 2) into ``out`` (eq. 3.2).

    With ``refract`` each point first moves to where it appears over the effective earth
    (same arc distance, azimuth and height on the sphere of ``effective_radius_m``);
    ``origin`` (3,) is the camera's apparent position. NaN behind the camera or beyond
    the lens's trusted radius. Returns how many points the scalar pass redid.
    """
    _wide_vectors()
    fx, fy, cx, cy, skew = lens[0], lens[1], lens[2], lens[3], lens[4]
    k1, k2, p1, p2, k3, r2_max = lens[5], lens[6], lens[7], lens[8], lens[9], lens[10]
    m = camera_from_ned
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = (
        m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2])
    o0, o1, o2 = origin[0], origin[1], origin[2]
    an, ae, ad = np.empty(_BLOCK), np.empty(_BLOCK), np.empty(_BLOCK)
    s1, s2, s3 = np.empty(_BLOCK), np.empty(_BLOCK), np.empty(_BLOCK)
    bu, bv = np.empty(_BLOCK), np.empty(_BLOCK)
    fine = np.empty(_BLOCK, dtype=np.bool_)
    n_slow = 0
    n_points = points.shape[0]
    for start in range(0, n_points, _BLOCK):
        size = min(_BLOCK, n_points - start)
        for j in range(size):  # rows -> columns, so that the loops below vectorise
            an[j], ae[j], ad[j], fine[j] = points[start + j, 0], points[start + j, 1], points[start + j, 2], True
        if refract:
            _rescale_block(an, ae, ad, size, radius_m, effective_radius_m, False, fine, s1, s2, s3, bu)
        for j in range(size):
            qn, qe, qd = an[j] - o0, ae[j] - o1, ad[j] - o2
            X = m00 * qn + m01 * qe + m02 * qd
            Y = m10 * qn + m11 * qe + m12 * qd
            Z = m20 * qn + m21 * qe + m22 * qd
            inv = 1.0 / Z
            x, y = X * inv, Y * inv
            xd, yd = distort(x, y, k1, k2, p1, p2, k3)
            keep = (Z > 0.0) & (x * x + y * y < r2_max)
            bu[j] = fx * xd + skew * yd + cx if keep else np.nan
            bv[j] = fy * yd + cy if keep else np.nan
        n_bad = 0
        for j in range(size if refract else 0):  # a count (vectorised), so that the usual block skips the loop below
            n_bad += not fine[j]
        for j in range(size if n_bad else 0):
            if fine[j]:
                continue
            n_slow += 1
            i = start + j
            n, e, d = _rescale_exact(points[i, 0], points[i, 1], points[i, 2], radius_m, effective_radius_m)
            qn, qe, qd = n - o0, e - o1, d - o2
            bu[j], bv[j] = camera_to_pixel(m00 * qn + m01 * qe + m02 * qd, m10 * qn + m11 * qe + m12 * qd,
                                           m20 * qn + m21 * qe + m22 * qd, lens, 0.0)
        for j in range(size):
            out[start + j, 0], out[start + j, 1] = bu[j], bv[j]
    return n_slow


@njit(cache=True, error_model="numpy", fastmath=_FMA, inline="always")
def _chord_step(x, y, xd, yd, i11, i12, i22, k1, k2, p1, p2, k3):
    """One step of the chord method (Newton with a fixed approximate inverse ``i`` of the
    Jacobian) towards distort(x, y) = (xd, yd)."""
    ex, ey = distort(x, y, k1, k2, p1, p2, k3)
    fx, fy = ex - xd, ey - yd
    return x - (i11 * fx + i12 * fy), y - (i12 * fx + i22 * fy)


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def _undistort_block(bu, bv, size, lens, bx, by, fine, xd_, yd_, i11_, i12_, i22_, step_):
    """:func:`pixel_to_normalized` for ``size`` pixels (columns ``bu``, ``bv``) in a fixed
    number of steps, into ``bx``, ``by``: start at the inverse series of the radial
    polynomial (less the tangential terms to first order), then two chord steps with
    the start's own Jacobian d start / d distorted (an inverse of the lens's Jacobian
    near the root, without a division). ``fine`` False
    unless the steps contract and the error bound of a contraction, s2^2 / (s1 - s2) for
    steps s1, s2, is at most 1e-14; the pixels that fail take up to three Newton steps
    (vectorised, the same test on their last two steps), and the caller redoes those
    still unsettled with Newton's method one by one.
    One short loop per step, so that the processor overlaps many pixels (``xd_`` ...
    ``step_`` are scratch columns)."""
    _wide_vectors()
    ifx, ify, cx, cy, skew = 1.0 / lens[0], 1.0 / lens[1], lens[2], lens[3], lens[4]
    k1, k2, p1, p2, k3 = lens[5], lens[6], lens[7], lens[8], lens[9]
    if k1 == 0.0 and k2 == 0.0 and p1 == 0.0 and p2 == 0.0 and k3 == 0.0:  # a pinhole: K^-1 only
        for j in range(size):
            by[j] = (bv[j] - cy) * ify
            bx[j] = (bu[j] - cx - skew * by[j]) * ifx
            fine[j] = True
        return
    # the radial polynomial's inverse series (Drap & Lefevre 2016)
    a1, a2, a3 = -k1, 3.0 * k1 * k1 - k2, -12.0 * k1 * k1 * k1 + 8.0 * k1 * k2 - k3
    for j in range(size):
        yd = (bv[j] - cy) * ify
        xd = (bu[j] - cx - skew * yd) * ifx
        # the start: the radial polynomial's inverse series less the first-order
        # tangential terms (within ~1e-7 of the root for a lens like the thesis cameras'),
        # with distort's shared factor taken out
        rd2 = xd * xd + yd * yd
        inverse = 1.0 + rd2 * (a1 + rd2 * (a2 + rd2 * a3))
        common = inverse - 2.0 * (p1 * yd + p2 * xd)
        # the chord: the start's own Jacobian (d start / d distorted), an inverse of the
        # lens's Jacobian near the root without a division
        slope = a1 + rd2 * (2.0 * a2 + 3.0 * a3 * rd2)
        i11_[j] = common + 2.0 * xd * (xd * slope - 2.0 * p2)
        i12_[j] = 2.0 * (xd * (yd * slope - p1) - p2 * yd)
        i22_[j] = common + 2.0 * yd * (yd * slope - 2.0 * p1)
        xd_[j], yd_[j] = xd, yd
        bx[j], by[j] = xd * common - p2 * rd2, yd * common - p1 * rd2
    # two chord steps, one loop each (short loops: the processor overlaps many pixels)
    for j in range(size):
        x, y = bx[j], by[j]
        bx[j], by[j] = _chord_step(x, y, xd_[j], yd_[j], i11_[j], i12_[j], i22_[j], k1, k2, p1, p2, k3)
        step_[j] = abs(bx[j] - x) + abs(by[j] - y)
    for j in range(size):
        x, y = bx[j], by[j]
        bx[j], by[j] = _chord_step(x, y, xd_[j], yd_[j], i11_[j], i12_[j], i22_[j], k1, k2, p1, p2, k3)
        first, second = step_[j], abs(bx[j] - x) + abs(by[j] - y)
        fine[j] = (second <= 0.5 * first) & (second * second <= _CONVERGED * (first - second))
        step_[j] = second
    n_bad = 0
    for j in range(size):  # a count (vectorised), so that the usual block skips the polish
        n_bad += not fine[j]
    # a strong lens (a wide angle's corners): the pixels the chord did not settle take
    # Newton steps (the Jacobian at each), vectorised over the block, before any of them
    # falls to the scalar pass
    for _ in range(_POLISH_STEPS):
        if n_bad == 0:
            break
        n_bad = 0
        for j in range(size):
            x, y, first = bx[j], by[j], step_[j]
            nx, ny, _ = _newton_step(x, y, xd_[j], yd_[j], k1, k2, p1, p2, k3)
            second = abs(nx - x) + abs(ny - y)
            settled = fine[j]
            bx[j] = x if settled else nx
            by[j] = y if settled else ny
            step_[j] = first if settled else second
            fine[j] = settled | ((second <= 0.5 * first) & (second * second <= _CONVERGED * (first - second)))
            n_bad += not fine[j]


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def rays_kernel(pixels, ned_from_camera, lens, out):
    """Observed pixels (N, 2) -> unit lines of sight (N, 3) NED into ``out``; NaN where
    no ray of the lens reaches the pixel."""
    m = ned_from_camera
    for i in range(pixels.shape[0]):
        x, y = pixel_to_normalized(pixels[i, 0], pixels[i, 1], lens)
        rn = m[0, 0] * x + m[0, 1] * y + m[0, 2]
        re = m[1, 0] * x + m[1, 1] * y + m[1, 2]
        rd = m[2, 0] * x + m[2, 1] * y + m[2, 2]
        inv = 1.0 / math.sqrt(rn * rn + re * re + rd * rd)
        out[i, 0], out[i, 1], out[i, 2] = rn * inv, re * inv, rd * inv


@njit(cache=True, error_model="numpy", fastmath=_FMA, inline="always")
def _sea_point(x, y, m, o0, o1, o2, c, sphere_r, r_from):
    """Where the ray of ideal normalised (x, y) from the apparent camera position
    (o0, o1, o2) meets the sphere of radius ``sphere_r`` centred at (0, 0, sphere_r);
    ``m`` = ned_from_camera as a tuple of 9, ``c`` = |origin|^2 - 2 o2 sphere_r. Also
    returns 1 / (r_from - down), which refraction from the sphere of ``r_from`` needs,
    from the same division, and whether the ray hits."""
    rn = m[0] * x + m[1] * y + m[2]
    re = m[3] * x + m[4] * y + m[5]
    rd = m[6] * x + m[7] * y + m[8]
    # |origin + t ray - (0, 0, r)|^2 = r^2, i.e. a t^2 + 2 b t + c = 0 with a = |ray|^2,
    # solved for the near root as c / (-b + sqrt(b^2 - a c)): no cancellation of r^2 terms
    b = rn * o0 + re * o1 + rd * o2 - rd * sphere_r
    disc = b * b - (rn * rn + re * re + rd * rd) * c
    far = -b + math.sqrt(disc)
    # r_from - down = ((r_from - o2) far - c rd) / far =: w / far; one division for both
    w = (r_from - o2) * far - c * rd
    q = 1.0 / (far * w)
    t = c * w * q
    hit = (disc > 0.0) & (far > 0.0) & (t > 0.0) & (c > 0.0)
    return o0 + t * rn, o1 + t * re, o2 + t * rd, far * far * q, hit


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def back_project_kernel(pixels, ned_from_camera, origin, sphere_radius_m, radius_m, effective_radius_m,
                        refract, lens, out):
    """Observed pixels (N, 2) -> their points on the sea (N, 3) NED into ``out``.

    The apparent ray from ``origin`` (the camera's apparent position) meets the sphere of
    ``sphere_radius_m``; with ``refract`` the point then moves back from the effective
    earth to the true one. NaN where the ray misses the sea or no ray reaches the pixel.
    Returns how many pixels the scalar pass redid.
    """
    _wide_vectors()
    r = ned_from_camera
    m = (r[0, 0], r[0, 1], r[0, 2], r[1, 0], r[1, 1], r[1, 2], r[2, 0], r[2, 1], r[2, 2])
    o0, o1, o2 = origin[0], origin[1], origin[2]
    c = o0 * o0 + o1 * o1 + o2 * o2 - 2.0 * o2 * sphere_radius_m
    on_sea = sphere_radius_m == effective_radius_m  # the points' height is 0 by construction
    r2_max = lens[10]
    bu, bv, bx, by = np.empty(_BLOCK), np.empty(_BLOCK), np.empty(_BLOCK), np.empty(_BLOCK)
    bn, be, bd = np.empty(_BLOCK), np.empty(_BLOCK), np.empty(_BLOCK)
    s1, s2, s3, s4, s5, s6 = (np.empty(_BLOCK), np.empty(_BLOCK), np.empty(_BLOCK), np.empty(_BLOCK),
                              np.empty(_BLOCK), np.empty(_BLOCK))
    fine = np.empty(_BLOCK, dtype=np.bool_)
    n_slow = 0
    n = pixels.shape[0]
    for start in range(0, n, _BLOCK):
        size = min(_BLOCK, n - start)
        for j in range(size):  # rows -> columns, so that the loops below vectorise
            bu[j], bv[j] = pixels[start + j, 0], pixels[start + j, 1]
        _undistort_block(bu, bv, size, lens, bx, by, fine, s1, s2, s3, s4, s5, s6)
        for j in range(size):
            x, y = bx[j], by[j]
            pn, pe, pd, inv, hit = _sea_point(x, y, m, o0, o1, o2, c, sphere_radius_m, effective_radius_m)
            hit = hit & (x * x + y * y < r2_max)
            # a miss is NaN from here on: refraction carries it through (its limit tests
            # are false for NaN, so it never asks for libm)
            bn[j] = pn if hit else np.nan
            be[j] = pe if hit else np.nan
            bd[j] = pd if hit else np.nan
            s4[j] = inv
        if refract:
            _rescale_block_inv(bn, be, bd, s4, size, effective_radius_m, radius_m, on_sea, fine, s1, s2, s3)
        n_bad = 0
        for j in range(size):  # a count (vectorised), so that the usual block skips the loop below
            n_bad += not fine[j]
        for j in range(size if n_bad else 0):
            if fine[j]:
                continue
            n_slow += 1
            x, y = pixel_to_normalized(bu[j], bv[j], lens)
            pn, pe, pd, _, hit = _sea_point(x, y, m, o0, o1, o2, c, sphere_radius_m, effective_radius_m)
            if refract and hit:
                pn, pe, pd = _rescale_exact(pn, pe, pd, effective_radius_m, radius_m)
            bn[j] = pn if hit else np.nan
            be[j] = pe if hit else np.nan
            bd[j] = pd if hit else np.nan
        for j in range(size):
            out[start + j, 0], out[start + j, 1], out[start + j, 2] = bn[j], be[j], bd[j]
    return n_slow


@njit(cache=True, error_model="numpy", fastmath=_FMA)
def project_w_kernel(w, yaw, pitch, roll, lens, z_min, out_u, out_v):
    """Thesis-frame directions ``w`` (K, W, 3) seen with K attitudes (radians) -> pixels
    (K, W) into ``out_u``, ``out_v``; NaN behind (Z <= z_min) or beyond r2_max."""
    m = np.empty((3, 3))
    for k in range(w.shape[0]):
        camera_from_w_into(yaw[k], pitch[k], roll[k], m)
        for j in range(w.shape[1]):
            wx, wy, wz = w[k, j, 0], w[k, j, 1], w[k, j, 2]
            out_u[k, j], out_v[k, j] = camera_to_pixel(
                m[0, 0] * wx + m[0, 1] * wy + m[0, 2] * wz, m[1, 0] * wx + m[1, 1] * wy + m[1, 2] * wz,
                m[2, 0] * wx + m[2, 1] * wy + m[2, 2] * wz, lens, z_min)


# ------------------------------------------------------------ numpy-level helpers
def project_camera_frame(directions_camera: np.ndarray, lens: np.ndarray) -> np.ndarray:
    """Camera-frame directions (N, 3) -> observed pixels (N, 2); NaN behind the camera
    or beyond the lens's trusted radius ``lens[10]``."""
    directions = np.ascontiguousarray(directions_camera, dtype=np.float64)
    out = np.empty((len(directions), 2))
    project_kernel(directions, _IDENTITY, _ZERO, 1.0, 1.0, False, lens, out)
    return out


_IDENTITY = np.eye(3)
_ZERO = np.zeros(3)
