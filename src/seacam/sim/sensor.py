"""The one camera sensor and optics model of every renderer.

The renderers produce a noise-free image of scene radiance as floats in [0, 1] (with
any lens distortion already applied geometrically, see :attr:`SensorModel.distortion`,
and small objects drawn with their exact sub-pixel coverage, :func:`pixel_coverage`);
:meth:`SensorModel.apply` turns it into what the camera would record: motion blur along
the image path of the exposure (:func:`motion_kernel`, thesis 2.2.2), optical blur
(Gaussian point spread), rolling-shutter row shifts, shot and read noise, quantisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import shapely
from numba import njit

from seacam.errors import BadInputError
from seacam.geometry import Distortion
from seacam.validate import in_range

__all__ = ["SensorModel", "pixel_coverage", "motion_kernel"]


@njit(cache=True)
def _quantise(signal, noise, full_scale, noise_scale, shot_scale, out):
    """out = round(clip(signal * full_scale + noise * std, 0, full_scale)), one pass; std is
    the read noise ``noise_scale`` with shot noise of variance ``signal * shot_scale`` added."""
    with_noise = noise.shape[0] == signal.shape[0]
    read2 = noise_scale * noise_scale
    for i in range(signal.shape[0]):
        out[i] = _count(signal[i], noise[i] if with_noise else 0.0, full_scale, read2,
                        noise_scale, shot_scale)


@njit(cache=True)
def _count(signal, z, full_scale, read2, noise_scale, shot_scale):
    """One value's count: round(clip(signal * full_scale + z * std, 0, full_scale)) with
    std the read noise (``read2`` its square) and shot noise of variance
    ``signal * shot_scale`` added; ``z`` a standard normal draw (0: no noise)."""
    value = signal * full_scale + 0.5
    if shot_scale > 0.0 and signal > 0.0:
        value += z * np.sqrt(read2 + signal * shot_scale)
    else:
        value += z * noise_scale
    if value < 0.0:
        value = 0.0
    elif value > full_scale:
        value = full_scale
    # value >= 0: truncation of value + 0.5 rounds half up; through int32, which AVX2
    # converts a vector at a time (a float to int64 it converts one value at a time)
    return np.int32(value)


def _ziggurat_tables(layers: int = 128):
    """Marsaglia & Tsang's (2000) ziggurat for the standard normal: (k, w, f) per layer,
    k the integer bound under which a draw lies inside the layer's rectangle, w the
    scale from a signed 32-bit integer to x, f the density at the layer's edge."""
    m1 = 2.0**31
    dn = tn = 3.442619855899  # the base layer's right edge r
    vn = 9.91256303526217e-3  # each layer's area
    k, w, f = np.zeros(layers, np.int64), np.zeros(layers), np.zeros(layers)
    q = vn / math.exp(-0.5 * dn * dn)
    k[0], w[0], w[-1] = int(dn / q * m1), q / m1, dn / m1
    f[0], f[-1] = 1.0, math.exp(-0.5 * dn * dn)
    for i in range(layers - 2, 0, -1):
        dn = math.sqrt(-2.0 * math.log(vn / dn + math.exp(-0.5 * dn * dn)))
        k[i + 1] = int(dn / tn * m1)
        tn = dn
        f[i], w[i] = math.exp(-0.5 * dn * dn), dn / m1
    return k, w, f


_ZIG_K, _ZIG_W, _ZIG_F = _ziggurat_tables()
_ZIG_R = 3.442619855899
_GOLDEN, _MIX1, _MIX2 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)


@njit(cache=True, inline="always")
def _mix64(z):
    """SplitMix64's output function: 64 well-mixed bits of a state."""
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def _splitmix64(state):
    """Steele, Lea & Flood's SplitMix64: (next state, 64 random bits)."""
    state = state + _GOLDEN
    return state, _mix64(state)


@njit(cache=True, inline="always")
def _uniform(state):
    """(next state, a uniform draw in (0, 1])."""
    state, bits = _splitmix64(state)
    return state, (float(bits >> np.uint64(11)) + 1.0) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def _ziggurat(bits, state, zk, zw, zf):
    """(next state, a standard normal draw) by the ziggurat from the 64-bit draw ``bits``
    (its layer from the low 7 bits, the position in it from the high 32), the wedges and
    the tail (Marsaglia's exponential method beyond r) exact; a draw rejected there is
    followed by fresh ones from the SplitMix64 ``state``."""
    while True:
        layer = int(bits & np.uint64(127))
        hz = int(bits >> np.uint64(32)) - 2147483648  # a signed 32-bit integer
        if abs(hz) < zk[layer]:
            return state, hz * zw[layer]
        if layer == 0:  # the tail beyond r
            while True:
                state, u1 = _uniform(state)
                state, u2 = _uniform(state)
                x = -math.log(u1) / _ZIG_R
                if -2.0 * math.log(u2) >= x * x:
                    return state, (_ZIG_R + x) if hz > 0 else -(_ZIG_R + x)
        x = hz * zw[layer]
        state, u = _uniform(state)
        if zf[layer] + u * (zf[layer - 1] - zf[layer]) < math.exp(-0.5 * x * x):
            return state, x
        state, bits = _splitmix64(state)


_NOISE_BLOCK = 1024  # normals drawn a block at a time (8 KiB: stays in the L1 cache)


@njit(cache=True)
def _quantise_streamed(signal, seed, full_scale, noise_scale, shot_scale, zk, zw, zf, out, first=0, with_noise=True):
    """:func:`_quantise` with the noise drawn in the same pass, no 4-byte normal per value
    written and read back; ``signal`` (and ``out``) hold the values ``first`` on of the
    image (a row of the fused pass, :func:`_sensor_rows`), a block of
    :data:`_NOISE_BLOCK` at a time (:func:`_normals_block`)."""
    z = np.zeros(_NOISE_BLOCK)
    halves = np.empty(_NOISE_BLOCK + 2, np.uint64)
    n = signal.shape[0]
    for start in range(0, n, _NOISE_BLOCK):
        m = min(_NOISE_BLOCK, n - start)
        if with_noise:
            _normals_block(seed, first + start, m, zk, zw, zf, halves, z)
        _count_block(signal[start:start + m], z, full_scale, noise_scale, shot_scale, out[start:start + m])


@njit(cache=True)
def _normals_block(seed, i0, m, zk, zw, zf, halves, z):
    """z[:m] = the standard normals of values i0 ... i0 + m - 1 (``halves`` (m + 2,)
    scratch). Value i's normal is a function of (seed, i) alone: the ziggurat (Marsaglia &
    Tsang's, a 32-bit draw: the layer from its low 7 bits, the position from its high 25)
    of half i % 2 of SplitMix64's (i // 2)-th output (its state seed + (i // 2 + 1)
    golden), which 99 % of draws pass at once; the rest go on (wedge, tail, retries) with
    the stream seeded by that output and half. So a block's draws carry no state from one
    to the next and its first loops have no call or exit, and one 64-bit mix serves two
    values."""
    base = np.uint64(seed)
    low = np.uint64(0xFFFFFFFF)
    pair0 = i0 >> 1
    for p in range((i0 + m + 1) // 2 - pair0):  # one mix, two 32-bit draws
        bits = _mix64(base + np.uint64(pair0 + p + 1) * _GOLDEN)
        halves[2 * p], halves[2 * p + 1] = bits & low, bits >> np.uint64(32)
    # slices: every index below is a loop counter (no negative-index wrap to test: vectorised)
    draws = halves[i0 & 1:(i0 & 1) + m]
    for j in range(m):  # the ziggurat's rectangles; NaN: go on below
        h = draws[j]
        layer = h & np.uint64(127)
        hz = np.int64(h & np.uint64(0xFFFFFF80)) - 2147483648
        # through int32 to float: AVX2 converts those a vector at a time, not int64s
        x = np.float64(np.int32(hz)) * zw[layer]
        z[j] = x if abs(hz) < zk[layer] else np.nan
    for j in range(m):
        if z[j] != z[j]:
            h = draws[j]
            # the 64-bit form _ziggurat reads (layer low, position high); its retries'
            # stream from the output and the half
            bits = ((h & np.uint64(0xFFFFFF80)) << np.uint64(32)) | (h & np.uint64(127))
            state = _mix64(base + np.uint64(((i0 + j) >> 1) + 1) * _GOLDEN) + np.uint64((i0 + j) & 1)
            z[j] = _ziggurat(bits, state, zk, zw, zf)[1]


@njit(cache=True)
def _count_block(values, z, full_scale, noise_scale, shot_scale, counts):
    """counts[j] = :func:`_count` of values[j] with the normal z[j] (zeros: no noise)."""
    read2 = noise_scale * noise_scale
    for j in range(values.shape[0]):
        counts[j] = _count(values[j], z[j], full_scale, read2, noise_scale, shot_scale)


@dataclass(frozen=True)
class SensorModel:
    """What the sensor does to the ideal image.

    Attributes
    ----------
    noise_std : float
        Gaussian read noise, grey levels of an 8-bit scale (0-255), whatever ``bit_depth``.
    blur_sigma_px : float
        Standard deviation of the Gaussian point spread (optics, motion), pixels; 0 = none.
    distortion : Distortion or None
        Lens distortion the renderer applies to the image geometry (None = ideal pinhole).
        It overrides the camera spec's own distortion while rendering.
    bit_depth : int
        8 gives uint8; 9-16 give uint16 with full scale 2**bit_depth - 1.
    full_well_e : float
        Electrons at full scale: shot noise has variance ``signal * full_well_e`` electrons
        (Poisson, drawn as its Gaussian limit); 0 = no shot noise.
    exposure_s : float
        Integration time; the renderers turn the camera's motion during it into the
        ``motion_px`` path given to :meth:`apply`.
    rolling_shutter_s : float
        Readout time from the first row to the last (0 = global shutter).
    noise_draw : str
        "generator": the normals come from numpy's Generator (``rng.standard_normal``);
        "stream": from one SplitMix64 stream seeded by ``rng``, drawn by a ziggurat in the
        quantising pass (the same distribution, several times faster on large frames; the
        sea renderers use it). Either is bit-identical for a given ``rng``; they give
        different bytes.
    """

    noise_std: float = 2.0
    blur_sigma_px: float = 0.8
    distortion: Distortion | None = None
    bit_depth: int = 8
    full_well_e: float = 0.0
    exposure_s: float = 0.0
    rolling_shutter_s: float = 0.0
    noise_draw: str = "generator"

    def __post_init__(self):
        in_range("noise_std", self.noise_std, 0.0, 255.0)
        in_range("blur_sigma_px", self.blur_sigma_px, 0.0, 50.0)
        in_range("full_well_e", self.full_well_e, 0.0, 1e9)
        in_range("exposure_s", self.exposure_s, 0.0, 10.0)
        in_range("rolling_shutter_s", self.rolling_shutter_s, 0.0, 1.0)
        if int(self.bit_depth) != self.bit_depth or not 8 <= self.bit_depth <= 16:
            raise BadInputError("bit_depth", f"must be an integer in [8, 16], got {self.bit_depth!r}")
        if self.noise_draw not in ("generator", "stream"):
            raise BadInputError("noise_draw", f"must be 'generator' or 'stream', got {self.noise_draw!r}")

    @property
    def full_scale(self) -> int:
        return 2 ** int(self.bit_depth) - 1

    @property
    def dtype(self):
        return np.uint8 if self.bit_depth == 8 else np.uint16

    def apply(self, image_float: np.ndarray, rng: np.random.Generator, motion_px: np.ndarray | None = None,
              row_shift_px: np.ndarray | None = None) -> np.ndarray:
        """Ideal radiance (H, W) or (H, W, C) floats in [0, 1] -> recorded integer image.

        Motion blur along ``motion_px`` ((K, 2) image displacements (du, dv) of the scene
        at K even instants of the exposure, pixels), rolling-shutter shifts ``row_shift_px``
        ((H, 2): (du, dv) of each row's readout instant), optical blur, then shot and read
        noise, then rounding and clipping to the bit depth. Deterministic for a given ``rng``.
        """
        image = np.asarray(image_float)
        if image.ndim not in (2, 3):
            raise BadInputError("image_float", f"must be (H, W) or (H, W, C), got {image.shape}")
        noise_scale = self.noise_std * self.full_scale / 255.0
        # shot noise: Gaussian limit of Poisson, variance signal * full_well electrons -> grey levels^2
        shot_scale = self.full_scale ** 2 / self.full_well_e if self.full_well_e > 0 else 0.0
        noisy = self.noise_std > 0 or self.full_well_e > 0
        out = np.empty(image.shape, dtype=self.dtype)
        if self.noise_draw == "stream":
            seed = int(rng.integers(0, 2**63)) if noisy else 0
            self._fused(image, motion_px, row_shift_px, seed, noisy, noise_scale, shot_scale, out)
            return out
        signal = np.ascontiguousarray(self.optics(image, motion_px, row_shift_px)).reshape(-1)
        if noisy:
            noise = rng.standard_normal(signal.size, dtype=np.float32)
        else:
            noise = np.zeros(1, dtype=np.float32)
        _quantise(signal, noise, float(self.full_scale), noise_scale, shot_scale, out.reshape(-1))
        return out

    def _gauss_size(self) -> int:
        """The optics blur's kernel size: out to 3.5 sigma."""
        return 2 * int(np.ceil(3.5 * self.blur_sigma_px)) + 1

    def optics(self, image: np.ndarray, motion_px: np.ndarray | None = None,
               row_shift_px: np.ndarray | None = None) -> np.ndarray:
        """The linear stages of :meth:`apply` one after the other over the whole image, as
        float32 (motion kernel, row shifts, Gaussian; borders mirrored). The "generator"
        noise draw quantises this; the "stream" one runs the same stages fused by rows."""
        work = np.asarray(image).astype(np.float32, copy=False)
        if motion_px is not None:
            kernel, anchor = motion_kernel(motion_px)
            if kernel.size > 1:
                work = cv2.filter2D(work, -1, kernel, anchor=anchor, borderType=cv2.BORDER_REFLECT)
        if row_shift_px is not None:
            work = _shift_rows(work, np.asarray(row_shift_px, np.float32))
        if self.blur_sigma_px > 0:
            size = self._gauss_size()  # BORDER_REFLECT keeps the edges unbiased
            work = cv2.GaussianBlur(work, (size, size), self.blur_sigma_px, borderType=cv2.BORDER_REFLECT)
        return work

    def _fused(self, image, motion_px, row_shift_px, seed, noisy, noise_scale, shot_scale, out):
        """:meth:`optics` and the streamed noise and quantisation in one pass over the rows
        (:func:`_sensor_rows`) into ``out``."""
        work = np.ascontiguousarray(image, np.float32)
        work = work.reshape(work.shape[0], work.shape[1], -1)
        kernel, anchor = motion_kernel(motion_px) if motion_px is not None else (np.ones((1, 1), np.float32), (0, 0))
        rows, cols = np.nonzero(kernel)  # row-major, the order cv2.filter2D sums them in
        gauss = (cv2.getGaussianKernel(self._gauss_size(), self.blur_sigma_px, ktype=cv2.CV_32F).ravel()
                 if self.blur_sigma_px > 0 else np.ones(1, np.float32))
        shift = (np.ascontiguousarray(row_shift_px, np.float64).reshape(-1, 2) if row_shift_px is not None
                 else np.zeros((0, 2)))
        if len(shift) not in (0, work.shape[0]):
            raise BadInputError("row_shift_px", f"must be ({work.shape[0]}, 2), got {np.shape(row_shift_px)}")
        motion_dv, motion_du, motion_w = _groups_of_four(rows - anchor[1], cols - anchor[0], kernel[rows, cols])
        r = len(gauss) // 2
        _, gauss_du, gauss_w = _groups_of_four(np.zeros(len(gauss)), np.arange(-r, r + 1), gauss)
        _sensor_rows(work, motion_dv, motion_du, motion_w, shift, gauss_du, gauss_w, seed, float(self.full_scale),
                     noise_scale, shot_scale, noisy, _ZIG_K, _ZIG_W, _ZIG_F, out.reshape(work.shape[0], -1))


def _shift_rows(image: np.ndarray, shift_px: np.ndarray) -> np.ndarray:
    """Each row v resampled at (u + du_v, v + dv_v): a rolling shutter's per-row pose
    (bilinear, mirrored at the edges as cv2's BORDER_REFLECT)."""
    work = np.ascontiguousarray(image, np.float32)
    flat = work.reshape(work.shape[0], work.shape[1], -1)
    out = np.empty_like(flat)
    _shift_rows_kernel(flat, np.ascontiguousarray(shift_px, np.float64), out)
    return out.reshape(work.shape)


@njit(cache=True, inline="always")
def _reflect(i, n):
    """Index i mirrored into [0, n) with the edge repeated (fedcba|abcdef|fedcba)."""
    i = i % (2 * n)
    return i if i < n else 2 * n - 1 - i


@njit(cache=True)
def _shift_rows_kernel(image, shift, out):
    """out[v, u] = image bilinear at (u + shift[v, 0], v + shift[v, 1]) (:func:`_shift_row`
    on the two source rows of each row)."""
    height, width, channels = image.shape
    for v in range(height):
        y = v + shift[v, 1]
        y0 = math.floor(y)
        i0, i1 = _reflect(int(y0), height), _reflect(int(y0) + 1, height)
        _shift_row(image[i0].reshape(-1), image[i1].reshape(-1), shift[v, 0], y - y0, width, channels,
                   out[v].reshape(-1))


@njit(cache=True, inline="always")
def _edge_columns(lo, hi, width):
    """The columns outside [lo, hi) (those whose sources mirror at an edge)."""
    edges = np.empty(lo + width - max(hi, lo), np.int64)
    edges[:lo] = np.arange(lo)
    edges[lo:] = np.arange(max(hi, lo), width)
    return edges


@njit(cache=True)
def _shift_row(row0, row1, x, fy, width, channels, dst):
    """dst[u] = bilinear at column u + x between two source rows (weights 1 - fy, fy),
    mirrored at the edges: one shift a row, so its weights are the row's (a fraction of
    what a general remap costs): inside the row the output is a fixed blend of four
    source values at one offset, a loop the compiler vectorises; only the columns near
    the edges mirror. Rows are flat (W * C,) float32."""
    x0 = math.floor(x)
    fx = np.float32(x - x0)
    fy = np.float32(fy)
    one = np.float32(1.0)
    base = int(x0)
    w00, w01 = (one - fy) * (one - fx), (one - fy) * fx
    w10, w11 = fy * (one - fx), fy * fx
    # columns u whose source columns u + base and u + base + 1 both lie inside
    lo, hi = min(max(-base, 0), width), min(max(width - 1 - base, 0), width)
    # slices, so that every index is a loop counter (no negative-index wrap to test: vectorised)
    a, b = lo * channels + base * channels, hi * channels + base * channels
    d = dst[lo * channels:hi * channels]
    p00, p01, p10, p11 = row0[a:b], row0[a + channels:b + channels], row1[a:b], row1[a + channels:b + channels]
    for q in range(d.shape[0]):
        d[q] = w00 * p00[q] + w01 * p01[q] + w10 * p10[q] + w11 * p11[q]
    for u in _edge_columns(lo, hi, width):
        j0, j1 = _reflect(u + base, width), _reflect(u + base + 1, width)
        for c in range(channels):
            dst[u * channels + c] = (w00 * row0[j0 * channels + c] + w01 * row0[j1 * channels + c]
                                     + w10 * row1[j0 * channels + c] + w11 * row1[j1 * channels + c])


@njit(cache=True, inline="always")
def _taps_at(s0, s1, s2, s3, o0, o1, o2, o3, w0, w1, w2, w3, u, width, channels, first, dst):
    """:func:`_correlate4` at one column u, its sources mirrored."""
    j0, j1 = _reflect(u + o0, width) * channels, _reflect(u + o1, width) * channels
    j2, j3 = _reflect(u + o2, width) * channels, _reflect(u + o3, width) * channels
    for c in range(channels):
        dst[u * channels + c] = ((np.float32(0.0) if first else dst[u * channels + c])
                                 + (w0 * s0[j0 + c] + w1 * s1[j1 + c] + w2 * s2[j2 + c] + w3 * s3[j3 + c]))


@njit(cache=True)
def _correlate4(s0, s1, s2, s3, offsets, weights, width, channels, first, dst):
    """dst[u] (+)= sum over four taps t of weights[t] * s_t[u + offsets[t]] along flat
    (W * C,) rows, mirrored at the edges: four taps in one pass over the row (a pass
    costs its memory traffic, not its arithmetic; unused taps have weight 0). ``first``:
    the first group of a sum starts from 0, not from dst (the same values as zeroing dst
    first, one pass over the row fewer)."""
    o0, o1, o2, o3 = offsets[0], offsets[1], offsets[2], offsets[3]
    w0, w1, w2, w3 = weights[0], weights[1], weights[2], weights[3]
    lo = min(max(max(-o0, -o1), max(max(-o2, -o3), 0)), width)  # columns whose sources all lie inside
    hi = max(min(min(width - o0, width - o1), min(min(width - o2, width - o3), width)), lo)
    n0, n1 = lo * channels, hi * channels
    d = dst[n0:n1]  # slices, so that every index is the loop counter (no negative-index wrap: vectorised)
    p0, p1 = s0[n0 + o0 * channels:n1 + o0 * channels], s1[n0 + o1 * channels:n1 + o1 * channels]
    p2, p3 = s2[n0 + o2 * channels:n1 + o2 * channels], s3[n0 + o3 * channels:n1 + o3 * channels]
    zero = np.float32(0.0)
    for q in range(d.shape[0]):  # one loop for both (a second copy of it cost compile time)
        d[q] = (zero if first else d[q]) + (w0 * p0[q] + w1 * p1[q] + w2 * p2[q] + w3 * p3[q])
    for u in range(lo):
        _taps_at(s0, s1, s2, s3, o0, o1, o2, o3, w0, w1, w2, w3, u, width, channels, first, dst)
    for u in range(hi, width):
        _taps_at(s0, s1, s2, s3, o0, o1, o2, o3, w0, w1, w2, w3, u, width, channels, first, dst)


def _groups_of_four(offsets_v, offsets_u, weights):
    """Taps padded with zero weights to a multiple of four: (G, 4) row and column offsets
    and weights for :func:`_correlate4`."""
    n = -(-len(weights) // 4) * 4
    pad = n - len(weights)
    return (np.concatenate([offsets_v, np.zeros(pad)]).astype(np.int64).reshape(-1, 4),
            np.concatenate([offsets_u, np.zeros(pad)]).astype(np.int64).reshape(-1, 4),
            np.concatenate([weights, np.zeros(pad)]).astype(np.float32).reshape(-1, 4))


@njit(cache=True)
def _motion_row(image, y, taps_dv, taps_du, taps_w, rows, keys):
    """Slot of ``rows`` holding row y (mirrored) of the image correlated with the motion
    kernel (taps in groups of four: row and column offsets from the anchor, weights),
    computed on a miss. ``keys`` says which row each slot holds: a collision only costs
    a recomputation."""
    height, width, channels = image.shape
    slot = y % keys.shape[0]
    if keys[slot] != y:
        dst = rows[slot]
        for g in range(taps_w.shape[0]):
            dv = taps_dv[g]
            _correlate4(image[_reflect(y + dv[0], height)].reshape(-1), image[_reflect(y + dv[1], height)].reshape(-1),
                        image[_reflect(y + dv[2], height)].reshape(-1), image[_reflect(y + dv[3], height)].reshape(-1),
                        taps_du[g], taps_w[g], width, channels, g == 0, dst)
        keys[slot] = y
    return slot


@njit(cache=True)
def _sensor_rows(image, taps_dv, taps_du, taps_w, shift, gauss_du, gauss_w, seed, full_scale, noise_scale, shot_scale,
                 with_noise, zk, zw, zf, out):
    """The sensor's stages in one pass over the rows, as :meth:`SensorModel.apply` runs them
    one after the other over the image (motion kernel, rolling-shutter row shifts, the
    separable Gaussian, streamed noise and quantisation; every border mirrored as cv2's
    BORDER_REFLECT): each output row from the few rows above and below it, kept in small
    rings of rows, so no stage writes a whole float image (a 4K RGB frame's is 100 MB a
    stage); the column blur, the noise and the counts a block of :data:`_NOISE_BLOCK`
    values at a time, which stays in the L1 cache. ``image`` (H, W, C) float32; the motion
    kernel's and the Gaussian's taps in groups of four (:func:`_groups_of_four`; the
    Gaussian's offsets -r..r, r = 0: none); ``shift`` (H, 2) or empty; ``out`` (H, W * C)
    integers."""
    height, width, channels = image.shape
    n = width * channels
    r = -int(gauss_du[0, 0])
    no_offsets = np.zeros(4, np.int64)
    with_shift = shift.shape[0] == height
    motion_rows = np.empty((2 * r + 8, n), np.float32)
    motion_keys = np.full(2 * r + 8, -1, np.int64)
    blurred = np.empty((2 * r + 1, n), np.float32)  # shifted rows blurred along the row
    blurred_keys = np.full(2 * r + 1, -1, np.int64)
    shifted = np.empty(n, np.float32)
    column = np.empty(_NOISE_BLOCK, np.float32)
    z = np.zeros(_NOISE_BLOCK)
    halves = np.empty(_NOISE_BLOCK + 2, np.uint64)
    ring = np.empty((gauss_w.shape[0], 4), np.int64)
    for v in range(height):
        for i in range(2 * r + 1):
            w = _reflect(v + i - r, height)
            s = w % (2 * r + 1)
            if blurred_keys[s] == w:
                continue
            if with_shift:
                y = w + shift[w, 1]
                y0 = math.floor(y)
                a0 = _motion_row(image, _reflect(int(y0), height), taps_dv, taps_du, taps_w, motion_rows,
                                 motion_keys)
                a1 = _motion_row(image, _reflect(int(y0) + 1, height), taps_dv, taps_du, taps_w, motion_rows,
                                 motion_keys)
                _shift_row(motion_rows[a0], motion_rows[a1], shift[w, 0], y - y0, width, channels, shifted)
                source = shifted
            else:  # the motion row itself (no other is computed before it is blurred)
                source = motion_rows[_motion_row(image, w, taps_dv, taps_du, taps_w, motion_rows, motion_keys)]
            dst = blurred[s]
            for g in range(gauss_w.shape[0]):
                _correlate4(source, source, source, source, gauss_du[g], gauss_w[g], width, channels, g == 0, dst)
            blurred_keys[s] = w
        for g in range(gauss_w.shape[0]):  # down the column: the rows at offsets gauss_du from v
            for t in range(4):
                ring[g, t] = _reflect(v + gauss_du[g, t], height) % (2 * r + 1)
        for start in range(0, n, _NOISE_BLOCK):
            m = min(_NOISE_BLOCK, n - start)
            block = column[:m]
            for g in range(gauss_w.shape[0]):
                # a row, then its slice: a C-contiguous 1-d array (vectorised), as every row here
                _correlate4(blurred[ring[g, 0]][start:start + m], blurred[ring[g, 1]][start:start + m],
                            blurred[ring[g, 2]][start:start + m], blurred[ring[g, 3]][start:start + m], no_offsets,
                            gauss_w[g], m, 1, g == 0, block)
            if with_noise:
                _normals_block(seed, v * n + start, m, zk, zw, zf, halves, z)
            _count_block(block, z, full_scale, noise_scale, shot_scale, out[v][start:start + m])


def motion_kernel(path_px: np.ndarray, oversample: int = 8) -> tuple[np.ndarray, tuple[int, int]]:
    """Blur kernel of a scene moving along ``path_px`` during the exposure.

    ``path_px`` (K, 2): displacement (du, dv) of the image at K even instants, pixels.
    The kernel is the time each displacement is held, splatted bilinearly along the
    path drawn ``oversample`` times finer; it sums to 1. Returns (kernel, anchor) for
    ``cv2.filter2D`` (which correlates: the kernel is flipped so that the output at x
    averages the ideal image at x - d(t)).
    """
    path = np.asarray(path_px, np.float64).reshape(-1, 2)
    if len(path) < 2:
        return np.ones((1, 1), np.float32), (0, 0)
    t = np.linspace(0.0, 1.0, len(path))
    fine = np.linspace(0.0, 1.0, (len(path) - 1) * oversample + 1)
    # the image point seen at x came from x - d: correlate with the reflected path
    du, dv = -np.interp(fine, t, path[:, 0]), -np.interp(fine, t, path[:, 1])
    u0, v0 = int(np.floor(du.min())), int(np.floor(dv.min()))
    width, height = int(np.floor(du.max())) - u0 + 2, int(np.floor(dv.max())) - v0 + 2
    kernel = np.zeros((height, width), np.float64)
    fu, fv = du - u0, dv - v0
    iu, iv = np.floor(fu).astype(int), np.floor(fv).astype(int)
    au, av = fu - iu, fv - iv
    for weight, ru, rv in (((1 - au) * (1 - av), 0, 0), (au * (1 - av), 1, 0), ((1 - au) * av, 0, 1), (au * av, 1, 1)):
        np.add.at(kernel, (iv + rv, iu + ru), weight)
    kernel /= kernel.sum()
    keep_r, keep_c = np.flatnonzero(kernel.sum(1) > 1e-12), np.flatnonzero(kernel.sum(0) > 1e-12)
    kernel = kernel[keep_r[0]:keep_r[-1] + 1, keep_c[0]:keep_c[-1] + 1]
    # anchor: the kernel element for zero displacement
    anchor = (-u0 - int(keep_c[0]), -v0 - int(keep_r[0]))
    if not (0 <= anchor[0] < kernel.shape[1] and 0 <= anchor[1] < kernel.shape[0]):
        # a path that never passes through zero: pad the kernel so that the anchor is inside
        pad_l, pad_t = max(0, -anchor[0]), max(0, -anchor[1])
        pad_r = max(0, anchor[0] - kernel.shape[1] + 1)
        pad_b = max(0, anchor[1] - kernel.shape[0] + 1)
        kernel = np.pad(kernel, ((pad_t, pad_b), (pad_l, pad_r)))
        anchor = (anchor[0] + pad_l, anchor[1] + pad_t)
    return kernel.astype(np.float32), anchor


def pixel_coverage(polygon_px: np.ndarray, width: int, height: int):
    """Exact fraction of each pixel covered by a polygon (the area of their intersection).

    ``polygon_px`` (M, 2) vertices (u, v), or a shapely (multi)polygon in pixels; pixel
    (u, v) is the unit square centred on it. Returns (row0, col0, coverage) with coverage
    a float32 (rows, cols) window of the image holding the polygon (empty when it lies
    outside the image). The areas come from the polygon's edges, each adding its signed
    area to the cells it crosses (the exact-coverage scan conversion of font rasterisers),
    then summed along the rows: one pass over the window, no per-pixel clipping.
    """
    if isinstance(polygon_px, shapely.Geometry):
        polygon = polygon_px
    else:
        polygon = shapely.Polygon(np.asarray(polygon_px, np.float64))
    if not polygon.is_valid:
        polygon = polygon.buffer(0)
    if polygon.is_empty or polygon.area <= 0:
        return 0, 0, np.zeros((0, 0), np.float32)
    umin, vmin, umax, vmax = polygon.bounds
    c0, r0 = max(0, int(np.floor(umin + 0.5))), max(0, int(np.floor(vmin + 0.5)))
    c1, r1 = min(width - 1, int(np.floor(umax + 0.5))), min(height - 1, int(np.floor(vmax + 0.5)))
    if c1 < c0 or r1 < r0:
        return 0, 0, np.zeros((0, 0), np.float32)
    if umin < c0 - 0.5 or vmin < r0 - 0.5 or umax > c1 + 0.5 or vmax > r1 + 0.5:
        polygon = shapely.intersection(polygon, shapely.box(c0 - 0.5, r0 - 0.5, c1 + 0.5, r1 + 0.5))
        if polygon.is_empty:
            return r0, c0, np.zeros((r1 - r0 + 1, c1 - c0 + 1), np.float32)
    rings = []
    for part in getattr(polygon, "geoms", [polygon]):
        if isinstance(part, shapely.Polygon):
            rings.append(np.asarray(part.exterior.coords, np.float64))
            rings += [np.asarray(hole.coords, np.float64) for hole in part.interiors]
    acc = np.zeros((r1 - r0 + 1, c1 - c0 + 3), np.float64)
    for ring in rings:  # the signed sum: a hole's edges take back what its exterior added
        _accumulate_edges(ring[:, 0] - (c0 - 0.5), ring[:, 1] - (r0 - 0.5), acc)
    area = np.abs(np.cumsum(acc, axis=1)[:, :c1 - c0 + 1])
    return r0, c0, np.minimum(area, 1.0).astype(np.float32)


@njit(cache=True)
def _accumulate_edges(xs, ys, acc):
    """Add each edge (x_i, y_i) -> (x_i+1, y_i+1) of a closed ring (cell (row, col) spans
    [col, col + 1) x [row, row + 1)) to ``acc``: the signed area between the edge and the
    cells' left sides, as differences along each row (R. Levien's font-rs accumulator)."""
    rows, cols = acc.shape
    for e in range(xs.shape[0] - 1):
        xa, ya, xb, yb = xs[e], ys[e], xs[e + 1], ys[e + 1]
        if ya == yb:
            continue
        direction = 1.0
        if ya > yb:
            direction = -1.0
            xa, ya, xb, yb = xb, yb, xa, ya
        dxdy = (xb - xa) / (yb - ya)
        x = xa
        y_first = max(int(math.floor(ya)), 0)
        if ya < 0.0:
            x -= ya * dxdy
        for y in range(y_first, min(rows, int(math.ceil(yb)))):
            dy = min(y + 1.0, yb) - max(float(y), ya)
            xnext = x + dxdy * dy
            d = dy * direction
            x0, x1 = (x, xnext) if x < xnext else (xnext, x)
            x0 = max(x0, 0.0)
            x1 = max(x1, 0.0)
            x0floor = math.floor(x0)
            x0i = int(x0floor)
            x1ceil = math.ceil(x1)
            x1i = int(x1ceil)
            if x1i <= x0i + 1:
                xmf = 0.5 * (x0 + x1) - x0floor
                acc[y, x0i] += d - d * xmf
                acc[y, x0i + 1] += d * xmf
            else:
                s = 1.0 / (x1 - x0)
                x0f = x0 - x0floor
                a0 = 0.5 * s * (1.0 - x0f) * (1.0 - x0f)
                x1f = x1 - x1ceil + 1.0
                am = 0.5 * s * x1f * x1f
                acc[y, x0i] += d * a0
                if x1i == x0i + 2:
                    acc[y, x0i + 1] += d * (1.0 - a0 - am)
                else:
                    a1 = s * (1.5 - x0f)
                    acc[y, x0i + 1] += d * (a1 - a0)
                    for xi in range(x0i + 2, x1i - 1):
                        acc[y, xi] += d * s
                    a2 = a1 + (x1i - x0i - 3) * s
                    acc[y, x1i - 1] += d * (1.0 - a2 - am)
                acc[y, x1i] += d * am
            x = xnext
