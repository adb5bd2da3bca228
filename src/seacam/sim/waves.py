"""The sea surface: a wind-wave spectrum drawn as periodic FFT height fields.

Spectra (frequency, rad/s): Pierson-Moskowitz for a fully developed sea by wind speed,
JONSWAP (Hasselmann et al. 1973) for a fetch-limited one; either may be rescaled to a
significant wave height asked for (Hs = 4 sqrt(m0)). Directions spread as cos^2s about
the wind. The surface is drawn as Tessendorf's random-phase field on two periodic
tiles ("cascades"): a coarse one resolving the peak, a fine one carrying the short waves
beyond the coarse tile's Nyquist (the slopes a close camera resolves). Heights and slopes
come out of inverse FFTs; their sum at any point is :meth:`WaveField.sample`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import scipy.fft
from numba import njit

from seacam.validate import in_range, positive

__all__ = ["G", "pierson_moskowitz", "jonswap", "WaveSpectrum", "WaveField", "significant_height_m",
           "whitecap_fraction", "unresolved_slope_variance"]

G = 9.80665  # m/s^2
_PM_ALPHA, _PM_BETA = 8.1e-3, 0.74


def pierson_moskowitz(omega: np.ndarray, wind_speed_mps: float) -> np.ndarray:
    """S(omega), m^2 s: alpha g^2 omega^-5 exp(-beta (g / (U omega))^4); U at 19.5 m."""
    omega = np.asarray(omega, np.float64)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s = _PM_ALPHA * G**2 / omega**5 * np.exp(-_PM_BETA * (G / (wind_speed_mps * omega)) ** 4)
    return np.where(omega > 0, s, 0.0)


def jonswap(omega: np.ndarray, wind_speed_mps: float, fetch_m: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP S(omega), m^2 s, with Hasselmann's fetch laws for alpha and the peak.

    alpha = 0.076 (U^2 / (F g))^0.22, omega_p = 22 (g^2 / (U F))^(1/3), peak enhancement
    gamma^r with sigma 0.07 below and 0.09 above the peak; U at 10 m.
    """
    omega = np.asarray(omega, np.float64)
    u, f = wind_speed_mps, fetch_m
    alpha = 0.076 * (u * u / (f * G)) ** 0.22
    omega_p = 22.0 * (G * G / (u * f)) ** (1.0 / 3.0)
    sigma = np.where(omega <= omega_p, 0.07, 0.09)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        r = np.exp(-((omega - omega_p) ** 2) / (2.0 * sigma**2 * omega_p**2))
        s = alpha * G**2 / omega**5 * np.exp(-1.25 * (omega_p / omega) ** 4) * gamma**r
    return np.where(omega > 0, s, 0.0)


def whitecap_fraction(wind_speed_mps: float) -> float:
    """Fraction of the sea covered by whitecaps, Monahan & O'Muircheartaigh (1980): 3.84e-6 U^3.41."""
    return float(min(1.0, 3.84e-6 * max(0.0, wind_speed_mps) ** 3.41))


def unresolved_slope_variance(wind_speed_mps: float) -> float:
    """Cox & Munk (1954) total mean-square slope of a clean sea, 0.003 + 5.12e-3 U."""
    return 0.003 + 5.12e-3 * max(0.0, wind_speed_mps)


@dataclass(frozen=True)
class WaveSpectrum:
    """A directional wind-sea spectrum.

    Attributes: wind_speed_mps; fetch_m (None = fully developed, Pierson-Moskowitz);
    wind_to_rad (the direction the waves travel to, clockwise from north);
    significant_height_m (None = as the spectrum gives, else rescaled to it); spread_s
    (the cos^2s exponent).
    """

    wind_speed_mps: float
    fetch_m: float | None = None
    wind_to_rad: float = 0.0
    significant_height_m: float | None = None
    spread_s: float = 4.0

    def __post_init__(self):
        in_range("wind_speed_mps", self.wind_speed_mps, 0.5, 40.0)
        if self.fetch_m is not None:
            in_range("fetch_km", self.fetch_m / 1000.0, 0.1, 5000.0)
        if self.significant_height_m is not None:
            in_range("significant_wave_height_m", self.significant_height_m, 0.0, 20.0)

    def _raw(self, omega):
        if self.fetch_m is None:
            return pierson_moskowitz(omega, self.wind_speed_mps)
        return jonswap(omega, self.wind_speed_mps, self.fetch_m)

    def _raw_m0(self) -> float:
        omega = np.linspace(1e-3, 40.0, 400_000)
        return float(np.trapezoid(self._raw(omega), omega))

    def scale(self) -> float:
        """Factor on the raw spectrum that gives the asked significant height."""
        if self.significant_height_m is None:
            return 1.0
        return (self.significant_height_m / 4.0) ** 2 / self._raw_m0()

    def omega_spectrum(self, omega: np.ndarray) -> np.ndarray:
        """S(omega), m^2 s."""
        return self._raw(omega) * self.scale()

    def m0(self) -> float:
        """Zeroth moment (height variance), m^2."""
        return self._raw_m0() * self.scale()

    def peak_wavelength_m(self) -> float:
        omega = np.linspace(0.05, 20.0, 20_000)
        omega_p = omega[int(np.argmax(self._raw(omega)))]
        return 2.0 * math.pi * G / omega_p**2

    def wavenumber_spectrum(self, kn: np.ndarray, ke: np.ndarray) -> np.ndarray:
        """F(k_n, k_e), m^4: variance density over the 2-D wavenumber plane.

        Deep-water dispersion omega = sqrt(g k): S_k(k) = S(omega) g / (2 omega); divided by
        k for the polar Jacobian; times the normalised cos^2s spreading.
        """
        k = np.hypot(kn, ke)
        with np.errstate(divide="ignore", invalid="ignore"):
            omega = np.sqrt(G * k)
            s_k = self.omega_spectrum(omega) * G / (2.0 * omega)
            theta = np.arctan2(ke, kn) - self.wind_to_rad
            s = self.spread_s
            spread = np.abs(np.cos(theta / 2.0)) ** (2.0 * s)
            f = s_k * spread / k
        f = np.where(k > 0, f, 0.0)
        # normalise the spreading numerically over the circle (exact for the grid's angles)
        angles = np.linspace(-math.pi, math.pi, 4097)[:-1]
        return f / (np.mean(np.abs(np.cos(angles / 2.0)) ** (2.0 * s)) * 2.0 * math.pi)


def significant_height_m(heights_m: np.ndarray) -> float:
    """Hs = 4 sqrt(m0) of a sampled surface, m0 its height variance."""
    return 4.0 * float(np.std(heights_m))


class _Cascade:
    """One periodic tile of side ``size_m`` with ``n`` x ``n`` cells holding wavenumbers in
    [k_min, k_max)."""

    def __init__(self, spectrum: WaveSpectrum, size_m: float, n: int, k_min: float, k_max: float,
                 rng: np.random.Generator, rotation_rad: float = 0.0):
        self.size_m, self.n = float(size_m), int(n)
        self.cell_m = self.size_m / self.n
        # the tile's axes are turned by rotation_rad from north/east, so that the repeats of
        # tiles of different sizes do not line up; its spectrum is turned back to match
        self.rotation_rad = float(rotation_rad)
        k1 = 2.0 * math.pi * scipy.fft.fftfreq(self.n, d=self.cell_m)
        self.kn, self.ke = np.meshgrid(k1, k1, indexing="ij")
        k = np.hypot(self.kn, self.ke)
        dk = 2.0 * math.pi / self.size_m
        c, s = math.cos(self.rotation_rad), math.sin(self.rotation_rad)
        world_kn, world_ke = c * self.kn - s * self.ke, s * self.kn + c * self.ke
        variance = spectrum.wavenumber_spectrum(world_kn, world_ke) * dk * dk
        variance[(k < k_min) | (k >= k_max)] = 0.0
        self.variance_m2 = float(variance.sum())
        # Tessendorf: h(k, t) = h0(k) e^{i w t} + conj(h0(-k)) e^{-i w t}; E|h0|^2 = F dk^2 / 2
        # random phases, amplitudes at their expected value: the drawn surface holds the
        # spectrum's variance, not one random sample of it (a peaked JONSWAP has few modes)
        amplitude = np.sqrt(variance / 2.0)
        self.h0 = amplitude * np.exp(2j * math.pi * rng.random(k.shape))
        self.h0_minus_conj = np.conj(self.h0[(-np.arange(self.n)) % self.n][:, (-np.arange(self.n)) % self.n])
        self.omega = np.sqrt(G * k)
        self.long_pass = None

    def fields(self, time_s: float) -> tuple[np.ndarray, ...]:
        """(height, d height/d x, d height/d y[, the long waves' d/dx, d/dy]) on the tile's
        grid (its own axes: rows x, columns y, turned by ``rotation_rad`` from north/east),
        float32 (n, n)."""
        return self.levels(time_s, 1)[0]

    def levels(self, time_s: float, count: int, long_slopes: bool = True) -> list[tuple[np.ndarray, ...]]:
        """:meth:`fields` averaged over footprints of 1, 2, 4, ... cells: level L is the
        surface low-passed by a pixel footprint of 2^L cells (a box's equivalent Gaussian,
        sigma = 2^L cell / sqrt 12, on its wavenumbers) and sampled on n / 2^L cells of
        2^L cells each, as a mip-map but exact (the sum of the tile's own modes). The long
        waves' slopes take the wider of the two filters (not computed without ``long_slopes``:
        the visible kernel does not read them; the other fields are the same values). Level 0
        is :meth:`fields`."""
        half = self.n // 2 + 1  # the fields are real: the half spectrum holds them (irfft2)
        if not hasattr(self, "_half"):
            cut = (slice(None), slice(0, half))
            long_pass = np.zeros((0, 0)) if self.long_pass is None else np.ascontiguousarray(self.long_pass[cut])
            # a grid's wavenumbers repeat their magnitude (signs, swapped axes, i^2 + j^2 alike):
            # ~1/5 of the half spectrum's frequencies are distinct, and each one's phase is then
            # one cosine and sine a frame (the same values: the same product omega t)
            frequencies, which = np.unique(self.omega[cut], return_inverse=True)
            self._half = tuple(np.ascontiguousarray(a) for a in (self.h0[cut], self.h0_minus_conj[cut], frequencies,
                                                                  which.reshape(self.n, half).astype(np.int32),
                                                                  self.kn[cut], self.ke[cut]))
            self._half += (long_pass,)
        h0, h0_minus_conj, frequencies, which, kn, ke, long_pass = self._half
        if not long_slopes:
            long_pass = np.zeros((0, 0))
        spectra = np.empty((3 if long_pass.size == 0 else 5,) + h0.shape, np.complex64)
        _evolve(h0, h0_minus_conj, frequencies, which, kn, ke, long_pass, float(time_s), spectra)
        out = []
        for level in range(count):
            m = self.n >> level
            if level == 0:
                part = spectra
            else:
                rows, box, long_box = self._filters(level)
                part = spectra[:, rows, :m // 2 + 1] * box
                if long_pass.size:  # the long waves' slopes: the wider filter of the two
                    part[3:] = spectra[1:3, rows, :m // 2 + 1] * long_box
            # the sum of the modes: no 1 / m^2 on the inverse ("forward" puts it on the forward
            # transform; m^2 is a power of two, so this is the backward transform times m^2 exactly)
            fields = scipy.fft.irfft2(part, s=(m, m), axes=(1, 2), workers=1, norm="forward")
            out.append(tuple(fields.astype(np.float32, copy=False)))
        return out

    def _filters(self, level: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Footprint level ``level``'s (>= 1) rows of the half spectrum below its Nyquist,
        its box filter (float32, on those rows and the first m / 2 + 1 columns) and the
        long waves' (the wider of the box and ``long_pass``; None without it): the same
        every frame, so found once a tile."""
        if not hasattr(self, "_level_filters"):
            self._level_filters = {}
        if level not in self._level_filters:
            m = self.n >> level
            half = self.n // 2 + 1
            k2 = (self.kn**2 + self.ke**2)[:, :half]
            rows = np.r_[0:m // 2, self.n - m // 2:self.n]  # the wavenumbers below the level's Nyquist
            sigma2 = (2.0**level * self.cell_m) ** 2 / 12.0
            box = np.exp(-0.5 * sigma2 * k2[rows, :m // 2 + 1]).astype(np.float32)
            long_box = None if self.long_pass is None else np.minimum(box, self.long_pass[:, :half][rows, :m // 2 + 1])
            self._level_filters[level] = (rows, box, long_box)
        return self._level_filters[level]


@njit(cache=True)
def _evolve(h0, h0_minus_conj, frequencies, which, kn, ke, long_pass, time_s, spectra):
    """Tessendorf's half spectrum at ``time_s`` into ``spectra`` (3 or 5, n, n/2 + 1)
    complex64, in one pass in double precision: the heights h = h0 e^{i w t} +
    conj(h0(-k)) e^{-i w t}, the slopes i k_x h, i k_y h and, where ``long_pass`` is not
    empty, the long waves' slopes (those times ``long_pass``); each mode's angular
    frequency w is ``frequencies[which[i, j]]`` (rad/s, the distinct ones)."""
    with_long = long_pass.size > 0
    cos_wt, sin_wt = np.empty(frequencies.size), np.empty(frequencies.size)
    for q in range(frequencies.size):
        wt = frequencies[q] * time_s
        cos_wt[q], sin_wt[q] = math.cos(wt), math.sin(wt)
    for i in range(h0.shape[0]):
        for j in range(h0.shape[1]):
            c, s = cos_wt[which[i, j]], sin_wt[which[i, j]]
            a, b = h0[i, j].real, h0[i, j].imag
            p, q = h0_minus_conj[i, j].real, h0_minus_conj[i, j].imag
            hr = (a * c - b * s) + (p * c + q * s)  # h0 (c + i s) + conj-term (c - i s)
            hi = (a * s + b * c) + (q * c - p * s)
            spectra[0, i, j] = complex(hr, hi)
            x, y = kn[i, j], ke[i, j]
            spectra[1, i, j] = complex(-x * hi, x * hr)  # i k_x h
            spectra[2, i, j] = complex(-y * hi, y * hr)
            if with_long:
                f = long_pass[i, j]
                spectra[3, i, j] = complex(-x * hi * f, x * hr * f)
                spectra[4, i, j] = complex(-y * hi * f, y * hr * f)


class WaveField:
    """The sea surface at one instant: heights and slopes, sampled anywhere.

    Parameters
    ----------
    spectrum : WaveSpectrum
    rng : numpy Generator (the phases)
    n : int
        Cells per tile side (a power of two).
    fine_cell_m : float
        Cell of the fine tile (the shortest resolved wave is two cells).
    """

    def __init__(self, spectrum: WaveSpectrum, rng: np.random.Generator, n: int = 256, fine_cell_m: float = 0.05):
        positive("fine_cell_m", fine_cell_m)
        self.spectrum = spectrum
        size = 8.0 * spectrum.peak_wavelength_m()
        cell = size / n
        self.cascades = [_Cascade(spectrum, size, n, 0.0, math.pi / cell, rng)]
        # the coarse tile also gives the slopes of its long waves alone (a Gaussian low-pass
        # of 6 cells): what moves a cloud's reflection, while the short waves blur it
        coarse = self.cascades[0]
        coarse.long_pass = np.exp(-0.5 * (6.0 * coarse.cell_m) ** 2 * (coarse.kn**2 + coarse.ke**2))
        # finer tiles, each 8 times finer than the one before, down to fine_cell_m; each takes
        # over the wavenumbers above the previous one's Nyquist, turned by the golden angle
        while cell > fine_cell_m * 1.01:
            next_cell = max(cell / 8.0, fine_cell_m)
            self.cascades.append(_Cascade(spectrum, next_cell * n, n, math.pi / cell, math.pi / next_cell, rng,
                                          rotation_rad=2.39996 * len(self.cascades)))
            cell = next_cell
        self.resolved_variance_m2 = sum(c.variance_m2 for c in self.cascades)
        # footprint levels of the coarse tile, down to tiles of 8 x 8 cells: it holds the
        # long waves, which a far pixel still resolves (the finer tiles fade out below a
        # pixel, their waves going to the unresolved slopes)
        self.level_counts = [max(1, int(math.log2(n)) - 2)] + [1] * (len(self.cascades) - 1)
        self.time_s = None
        self._tiles = None
        self._levels = None

    @property
    def shortest_wavelength_m(self) -> float:
        return 2.0 * self.cascades[-1].cell_m

    def at(self, time_s: float, coarse_levels: int | None = None, long_slopes: bool = True) -> "WaveField":
        """Evaluate the tiles at ``time_s`` (cached for the same time), the coarse tile with
        its first ``coarse_levels`` footprint levels (level 0 the tile itself; None: all
        ``level_counts[0]``): a frame whose pixels all see the sea close by reads none of
        the far levels, and their inverse FFTs are a third of a near-nadir frame's tiles.
        Without ``long_slopes`` the coarse tile's long-wave slopes (two of its five inverse
        FFTs a level) are not computed unless they already are."""
        wanted = self.level_counts[0] if coarse_levels is None else min(max(int(coarse_levels), 1),
                                                                           self.level_counts[0])
        has_long = self._levels is not None and len(self._levels[0][0]) > 3
        if self.time_s != time_s or len(self._levels[0]) < wanted or (long_slopes and not has_long):
            counts = [wanted] + self.level_counts[1:]
            self._levels = [c.levels(time_s, count, long_slopes) for c, count in zip(self.cascades, counts)]
            self._tiles = [levels[0] for levels in self._levels]
            self.time_s = time_s
        return self

    def max_height_m(self) -> float:
        """An upper bound of :meth:`sample`'s height anywhere at the evaluated time: the
        sum of each tile's largest height (a tile's weight is at most 1)."""
        if getattr(self, "_max_height", (None,))[0] != self.time_s:
            self._max_height = (self.time_s, sum(float(np.abs(tiles[0]).max()) for tiles in self._tiles))
        return self._max_height[1]

    def grid(self, cascade: int = 0) -> np.ndarray:
        """Heights of one tile on its own grid, (n, n) metres (for statistics)."""
        return self._tiles[cascade][0]

    def sample(self, north_m: np.ndarray, east_m: np.ndarray, min_wavelength_m: np.ndarray | float = 0.0):
        """(height, slope_n, slope_e) at points (float32 arrays of any one shape).

        A tile whose cells are much shorter than ``min_wavelength_m`` (what one pixel
        spans there) is left out: its waves are below the pixel and belong to the
        unresolved slope statistics, not to a sampled (aliased) value.
        """
        return self._sample(north_m, east_m, min_wavelength_m, True)

    def sample_height(self, north_m: np.ndarray, east_m: np.ndarray,
                      min_wavelength_m: np.ndarray | float = 0.0) -> np.ndarray:
        """:meth:`sample`'s height alone (the same float32 values, m), the slopes not
        sampled: what objects riding the waves and the waves hiding them need."""
        return self._sample(north_m, east_m, min_wavelength_m, False)[0]

    def _sample(self, north_m, east_m, min_wavelength_m, with_slopes: bool):
        """:meth:`sample`; without ``with_slopes`` the slopes stay zero (one remap a tile, not three)."""
        height = np.zeros(np.shape(north_m), np.float32)
        slope_n = np.zeros(np.shape(north_m), np.float32)
        slope_e = np.zeros(np.shape(north_m), np.float32)
        for cascade, tiles in zip(self.cascades, self._tiles):
            c, s = math.cos(cascade.rotation_rad), math.sin(cascade.rotation_rad)
            north = (c * np.asarray(north_m) + s * np.asarray(east_m)).astype(np.float32)
            east = (-s * np.asarray(north_m) + c * np.asarray(east_m)).astype(np.float32)
            # rows = north, columns = east; cv2.remap wants (x = column, y = row) maps
            x = np.mod(east / np.float32(cascade.cell_m), cascade.n).astype(np.float32)
            y = np.mod(north / np.float32(cascade.cell_m), cascade.n).astype(np.float32)
            ratio = np.asarray(min_wavelength_m, np.float32) / np.float32(2.0 * cascade.cell_m)
            weight = np.clip(2.0 - ratio, 0.0, 1.0).astype(np.float32)
            if np.all(weight == 0) or x.size == 0:
                continue
            shape = x.shape
            # cv2.remap wants maps under 32767 a side: lay the points out in rows of 4096
            # (fewer points: one row of their number, not one padded to 4096)
            size = x.size
            row = max(min(size, 4096), 1)
            padded = -(-size // row) * row
            xr = np.pad(x.ravel(), (0, padded - size)).reshape(-1, row)
            yr = np.pad(y.ravel(), (0, padded - size)).reshape(-1, row)
            values = [cv2.remap(tile, xr, yr, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP).ravel()[:size]
                      .reshape(shape) for tile in (tiles[:3] if with_slopes else tiles[:1])]
            height += values[0] * weight
            if not with_slopes:
                continue
            # slopes from the tile's axes back to north/east
            slope_n += (c * values[1] - s * values[2]) * weight
            slope_e += (s * values[1] + c * values[2]) * weight
        return height, slope_n, slope_e
