"""The air between a thermal camera and the sea (LWIR, 8-14 um): how much of a radiance
survives a path, and what the air adds.

Observed radiance over a path of range r: tau L + (1 - tau) L_air (the air at
temperature T_air emits what it absorbs), with the band's transmittance
tau(r) = int B(lambda, T_air) exp(-k(lambda) r) / int B(lambda, T_air) over 8-14 um
(Beer-Lambert at each wavelength, then the band's mean: far paths keep the window's
clearest wavelengths, so tau falls slower than exp(-k_mean r) there; at 20 km in 13 C,
80 % air 0.093 against 0.041). The spectral extinction k(lambda) is the sum of

- the water-vapour continuum, which dominates the 8-12 um window at sea level (Roberts,
  Selby & Biberman 1976, Appl. Opt. 15, 2085: k(nu) = [4.18 + 5578 exp(-7.87e-3 nu)]
  exp[1800 (1/T - 1/296)] cm^2 g^-1 atm^-1, times (e + 0.002 P) and the vapour's density,
  nu in cm^-1), from the absolute humidity (air temperature and relative humidity,
  Magnus' saturation pressure, Alduchov & Eskridge 1996);
- the aerosol of the haze, from the visibility: Koschmieder's 3.912 / V at 0.55 um,
  scaled to the wavelength as (lambda / 0.55)^-q with Kim, McArthur & Korevaar's (2001,
  Proc. SPIE 4214) q by visibility (q 0 in fog: droplets are grey);

``lwir_extinction_per_m`` is their Planck-weighted band mean (the slope of tau at r = 0,
the weak-absorption limit); :class:`LwirPath` is the band's tau(r) tabulated. Lines (the band edges'
water-vapour lines, CO2 beyond 13 um) are not in; the paths to the sea are in the air at
the sea (one air for every height below the camera).

The clear sky (:func:`clear_sky_radiance`, tabulated by :func:`clear_sky_table`) comes from
the same air, stacked in an :class:`AirColumn`: the water vapour's density falls as
exp(-z / H_v) (H_v ~2 km; Reitan's 1963 fit of precipitable water to the surface dew
point gives 1.8 km), the temperature by a lapse rate (6.5 K/km, ISO 2533's standard
atmosphere, constant above its 11 km tropopause), the pressure as exp(-z / 8 km) and the
haze's aerosol as exp(-z / 1 km) (OPAC's maritime aerosol, Hess, Koepke & Schult 1998,
BAMS 79, 831). The extinction at height z is the continuum's at that vapour density,
vapour pressure (its self-broadening: the self part falls twice as fast as the vapour)
and temperature, plus the aerosol's; a ray's absorber amount is its equivalent range at
the sea, u = int k(z(s)) / k(0) ds along the ray over the curved (effective) earth, so
its band transmittance is the sea path's tau(u) (the continuum's spectral shape is the
same at every height in Roberts' fit; the aerosol's differs: 5 % of k at a visibility
of 10 km, 2 % at 30 km). The sky's radiance is the band form of Schwarzschild's solution:
the sum over the ray's steps of B(T(z)) times the drop of tau(u) over the step; what the
continuum leaves out of the band (the band edges' water lines, CO2, ozone) is one grey
absorber mixed with the vapour (tau(u) exp(-beta u)), beta the one that gives the scene's
clear zenith (none where the continuum alone is as warm).
At elevation 0 the ray's u is ~100 km of sea air: tau ~0, the sky the air's radiance
(less the lapse along the grazing path), as the far sea's (1 - tau) L_air.

The range to the sea along a ray follows the curved earth (an effective radius for
refraction, as :mod:`seacam.geometry.earth`): near the horizon it is twice the flat
sea's h / sin(depression).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["saturation_vapour_pressure_hpa", "absolute_humidity_g_m3", "continuum_absorption_per_m",
           "aerosol_extinction_per_m", "lwir_extinction_per_m", "LwirPath", "transmittance", "through_air",
           "path_transmittance", "sea_range_m", "band_radiance", "AirColumn", "clear_sky_radiance", "SkyTable",
           "clear_sky_table", "rest_extinction_per_m", "sky_lookup"]

_C1, _C2 = 1.191042972e-16, 1.438776877e-2  # 2 h c^2 (W m^2 / sr), h c / k (m K)
_STANDARD_PRESSURE_HPA = 1013.25
_FOREIGN_BROADENING = 0.002  # Roberts et al.'s gamma: N2/O2 broaden the continuum 500x less than H2O
_WATER_VAPOUR_GAS_CONSTANT = 461.5  # J kg^-1 K^-1
PRESSURE_SCALE_HEIGHT_M = 8000.0  # the air's pressure (the continuum's foreign broadening)
AEROSOL_SCALE_HEIGHT_M = 1000.0  # OPAC's maritime aerosol (Hess, Koepke & Schult 1998)
TROPOPAUSE_K = 216.65  # ISO 2533: the standard atmosphere is isothermal above 11 km


def band_radiance(temperature_k, band_um=(8.0, 14.0)) -> np.ndarray:
    """Planck radiance integrated over the band, W m^-2 sr^-1."""
    wavelength = np.linspace(band_um[0], band_um[1], 601)[:, None] * 1e-6
    t = np.atleast_1d(np.asarray(temperature_k, np.float64))[None, :]
    spectral = _C1 / wavelength**5 / np.expm1(_C2 / (wavelength * t))
    return np.trapezoid(spectral, wavelength[:, 0], axis=0).reshape(np.shape(temperature_k))


_LUT_T = np.linspace(180.0, 420.0, 2401)  # kelvin, every 0.1 K
_LUT_L = band_radiance(_LUT_T)


def saturation_vapour_pressure_hpa(air_temperature_c):
    """Saturation vapour pressure over water, hPa (Magnus, Alduchov & Eskridge 1996)."""
    t = np.asarray(air_temperature_c, np.float64)
    return 6.1094 * np.exp(17.625 * t / (t + 243.04))


def absolute_humidity_g_m3(air_temperature_c, relative_humidity):
    """Water vapour density, g m^-3, at a temperature (C) and relative humidity (0..1):
    e / (R_v T), R_v = 461.5 J kg^-1 K^-1."""
    e_pa = 100.0 * relative_humidity * saturation_vapour_pressure_hpa(air_temperature_c)
    return 1000.0 * e_pa / (461.5 * (np.asarray(air_temperature_c, np.float64) + 273.15))


def continuum_absorption_per_m(wavelength_um, air_temperature_c: float, relative_humidity: float,
                               pressure_hpa: float = _STANDARD_PRESSURE_HPA):
    """The water-vapour continuum's absorption coefficient, m^-1, at wavelengths (um)
    (Roberts, Selby & Biberman 1976; fitted on 8-12 um, extrapolated to 14 um)."""
    nu = 1e4 / np.asarray(wavelength_um, np.float64)  # cm^-1
    t_k = air_temperature_c + 273.15
    k = (4.18 + 5578.0 * np.exp(-7.87e-3 * nu)) * math.exp(1800.0 * (1.0 / t_k - 1.0 / 296.0))  # cm^2 g^-1 atm^-1
    e_hpa = relative_humidity * float(saturation_vapour_pressure_hpa(air_temperature_c))
    broadening_atm = (e_hpa + _FOREIGN_BROADENING * (pressure_hpa - e_hpa)) / _STANDARD_PRESSURE_HPA
    density_g_cm3 = float(absolute_humidity_g_m3(air_temperature_c, relative_humidity)) * 1e-6
    return k * broadening_atm * density_g_cm3 * 100.0  # per cm -> per m


def _kim_exponent(visibility_km: float) -> float:
    """Kim et al.'s (2001) wavelength exponent q of the aerosol extinction by visibility."""
    if visibility_km > 50.0:
        return 1.6
    if visibility_km > 6.0:
        return 1.3
    if visibility_km > 1.0:
        return 0.16 * visibility_km + 0.34
    if visibility_km > 0.5:
        return visibility_km - 0.5
    return 0.0


def aerosol_extinction_per_m(wavelength_um, visibility_km: float):
    """The haze's extinction, m^-1: Koschmieder's 3.912 / V at 0.55 um times
    (lambda / 0.55)^-q (Kim et al. 2001)."""
    ratio = np.asarray(wavelength_um, np.float64) / 0.55
    return 3.912 / (visibility_km * 1000.0) * ratio ** -_kim_exponent(visibility_km)


def _spectral_extinction(air_temperature_c: float, relative_humidity: float, visibility_km: float, band_um):
    """(wavelengths um, k(lambda) m^-1, Planck weights at the air's temperature) over the band."""
    wavelength = np.linspace(band_um[0], band_um[1], 601)
    planck = 1.0 / (wavelength**5 * np.expm1(_C2 / (wavelength * 1e-6 * (air_temperature_c + 273.15))))
    spectral = (continuum_absorption_per_m(wavelength, air_temperature_c, relative_humidity)
                + aerosol_extinction_per_m(wavelength, visibility_km))
    return wavelength, spectral, planck


def lwir_extinction_per_m(air_temperature_c: float, relative_humidity: float, visibility_km: float,
                          band_um=(8.0, 14.0)) -> float:
    """Band-averaged extinction, m^-1: continuum plus aerosol, weighted over the band by
    the Planck radiance at the air's temperature (tau's slope at zero range)."""
    wavelength, spectral, planck = _spectral_extinction(air_temperature_c, relative_humidity, visibility_km, band_um)
    return float(np.trapezoid(spectral * planck, wavelength) / np.trapezoid(planck, wavelength))


def _aerosol_share(air_temperature_c: float, relative_humidity: float, visibility_km: float) -> float:
    """The aerosol's share of the band-averaged extinction at the sea (0..1)."""
    total = lwir_extinction_per_m(air_temperature_c, relative_humidity, visibility_km)
    if total <= 0.0:
        return 0.0
    wavelength = np.linspace(8.0, 14.0, 601)
    planck = 1.0 / (wavelength**5 * np.expm1(_C2 / (wavelength * 1e-6 * (air_temperature_c + 273.15))))
    aerosol = np.trapezoid(aerosol_extinction_per_m(wavelength, visibility_km) * planck, wavelength)
    return float(aerosol / np.trapezoid(planck, wavelength) / total)


_PATH_NODES = 4097  # tau every ~98 m to 400 km: linear between is within (k step)^2 / 8 ~ 3e-5 (0.0002 K)


@dataclass(frozen=True)
class LwirPath:
    """The 8-14 um band's transmittance tau(r), tabulated every ``step_m`` from r = 0
    (``tau`` (N,) float64; beyond the table the last value)."""

    step_m: float
    tau: np.ndarray

    @classmethod
    def grey(cls, extinction_per_m: float, max_range_m: float = 400e3) -> "LwirPath":
        """One extinction at every wavelength (an explicit ``lwir_extinction_per_km``): exp(-k r)."""
        ranges = np.linspace(0.0, max_range_m, _PATH_NODES)
        return cls(float(ranges[1]), np.exp(-float(extinction_per_m) * ranges))

    @classmethod
    def of_air(cls, air_temperature_c: float, relative_humidity: float, visibility_km: float,
               band_um=(8.0, 14.0), max_range_m: float = 400e3) -> "LwirPath":
        """The band's mean of exp(-k(lambda) r), Planck-weighted at the air's temperature."""
        wavelength, spectral, planck = _spectral_extinction(air_temperature_c, relative_humidity, visibility_km,
                                                            band_um)
        ranges = np.linspace(0.0, max_range_m, _PATH_NODES)
        weights = planck / np.trapezoid(planck, wavelength)
        tau = np.trapezoid(weights[None, :] * np.exp(-ranges[:, None] * spectral[None, :]), wavelength, axis=1)
        return cls(float(ranges[1]), np.minimum(tau, 1.0))

    def transmittance(self, range_m):
        """tau at ``range_m`` (m), linear between the table's nodes."""
        return np.interp(np.asarray(range_m, np.float64) / self.step_m, np.arange(self.tau.size), self.tau)


@njit(cache=True, inline="always")
def path_transmittance(tau, step_m, range_m):
    """:meth:`LwirPath.transmittance` for one range, for the kernels."""
    x = range_m / step_m
    i = int(x)
    if i >= tau.size - 1:
        return tau[tau.size - 1]
    f = x - i
    return tau[i] * (1.0 - f) + tau[i + 1] * f


def transmittance(range_m, extinction_per_m: float):
    """Beer-Lambert at one extinction: the share of a radiance that survives ``range_m`` of air."""
    return np.exp(-extinction_per_m * np.asarray(range_m, np.float64))


def through_air(radiance, range_m, path: LwirPath, air_radiance: float):
    """What a camera records of a surface's radiance (W m^-2 sr^-1) seen over ``range_m``:
    tau L + (1 - tau) L_air, tau the path's band transmittance."""
    tau = path.transmittance(range_m)
    return tau * np.asarray(radiance, np.float64) + (1.0 - tau) * air_radiance


@njit(cache=True, inline="always")
def sea_range_m(down, altitude, radius):
    """Range (m) along a ray with down component ``down`` (sine of its depression) from
    ``altitude`` above a sphere of ``radius`` (the effective one, for refraction) to the
    sea; a ray that misses the sea (at or above the horizon): the tangent's range
    sqrt(h (2R + h))."""
    r_h = radius + altitude
    tangent2 = altitude * (2.0 * radius + altitude)
    b = r_h * down
    disc = b * b - tangent2
    if down <= 0.0 or disc <= 0.0:
        return math.sqrt(tangent2)
    # the nearer root of |c + t d| = R, written without cancellation: tangent2 / (b + sqrt(disc))
    return tangent2 / (b + math.sqrt(disc))


@dataclass(frozen=True)
class AirColumn:
    """The air above the sea for the LWIR sky: at the sea its temperature (C), relative
    humidity (0..1) and visibility (km); above, the vapour density falls as
    exp(-z / ``vapour_scale_height_m``), the temperature by ``lapse_rate_k_per_m`` (down
    to the tropopause's 216.65 K), the pressure as exp(-z / 8 km), the aerosol as
    exp(-z / 1 km). No condensation: the vapour is the profile's at every height."""

    air_temperature_c: float
    relative_humidity: float
    visibility_km: float
    vapour_scale_height_m: float = 2000.0
    lapse_rate_k_per_m: float = 0.0065

    @property
    def top_m(self) -> float:
        """Where the sky's rays stop: 8 scale heights of vapour (the continuum there is e^-16 of the sea's)."""
        return 8.0 * max(self.vapour_scale_height_m, AEROSOL_SCALE_HEIGHT_M)

    def temperature_k(self, height_m):
        """The air's temperature at heights (m above the sea), K."""
        t0 = self.air_temperature_c + 273.15
        return np.maximum(t0 - self.lapse_rate_k_per_m * np.maximum(height_m, 0.0), min(TROPOPAUSE_K, t0))

    def extinction_ratio(self, height_m):
        """k(z) / k(0) of the band-averaged extinction at heights (m): the continuum
        (Roberts: density x (e + gamma (P - e)) x exp[1800 (1/T - 1/296)], so its self
        part falls as the vapour squared) and the aerosol, each by its share at the sea."""
        z = np.maximum(np.asarray(height_m, np.float64), 0.0)
        t0, t = self.air_temperature_c + 273.15, self.temperature_k(z)
        density = np.exp(-z / self.vapour_scale_height_m)  # of the sea's
        e0 = self.relative_humidity * float(saturation_vapour_pressure_hpa(self.air_temperature_c))
        e = e0 * density * t / t0  # e = rho R_v T
        p = _STANDARD_PRESSURE_HPA * np.exp(-z / PRESSURE_SCALE_HEIGHT_M)
        broadening0 = e0 + _FOREIGN_BROADENING * (_STANDARD_PRESSURE_HPA - e0)
        continuum = density * (e + _FOREIGN_BROADENING * (p - e)) / broadening0 * np.exp(1800.0 * (1.0 / t - 1.0 / t0))
        share = _aerosol_share(self.air_temperature_c, self.relative_humidity, self.visibility_km)
        return (1.0 - share) * continuum + share * np.exp(-z / AEROSOL_SCALE_HEIGHT_M)


def _ray_heights(sine, origin_altitude_m: float, radius_m: float, top_m: float, steps: int):
    """Path lengths s (E, steps + 1) from the origin to where rays of sine elevation
    ``sine`` (E,) reach ``top_m``, and the heights above the sphere along them: z(s) =
    sqrt(r0^2 + s^2 + 2 r0 s sin e) - R (a ray below the horizontal first falls, to its
    tangent point)."""
    r0, r_top = radius_m + origin_altitude_m, radius_m + top_m
    sine = np.asarray(sine, np.float64)[:, None]
    length = -r0 * sine + np.sqrt(r0 * r0 * sine * sine + r_top * r_top - r0 * r0)
    s = length * np.linspace(0.0, 1.0, steps + 1)[None, :]
    return s, np.sqrt(r0 * r0 + s * s + 2.0 * r0 * s * sine) - radius_m


def _equivalent_range_m(column: AirColumn, s, z):
    """The rays' cumulative equivalent sea-level range u(s) = int k(z) / k(0) ds (trapezoids)."""
    ratio = column.extinction_ratio(z)
    return np.concatenate([np.zeros((s.shape[0], 1)),
                           np.cumsum(0.5 * (ratio[:, 1:] + ratio[:, :-1]) * np.diff(s, axis=1), axis=1)], axis=1)


def _column_band_radiance(temperature_k):
    return np.interp(temperature_k, _LUT_T, _LUT_L)


def clear_sky_radiance(sine_elevation, column: AirColumn, path: "LwirPath", origin_altitude_m: float,
                       radius_m: float, rest_per_m: float = 0.0, steps: int = 400):
    """The clear LWIR sky (W m^-2 sr^-1) along rays of sine elevation ``sine_elevation``
    (E,) leaving ``origin_altitude_m`` above a sphere of ``radius_m`` (the effective one):
    sum over the ray's ``steps`` of B(T(z)) (tau(u_i) - tau(u_i+1)), tau(u) the ``path``'s
    band transmittance at the equivalent sea-level range u times exp(-rest_per_m u) (the
    rest of the band's absorbers, grey, mixed with the vapour). A ray that would meet the
    sea is taken at its tangent. 400 steps are within 2 mK of 6400 (13 C, 80 %, 12 m up,
    every elevation). Returns (radiance (E,), tau to the top (E,))."""
    r0 = radius_m + origin_altitude_m
    tangent = -math.sqrt(max(1.0 - (radius_m / r0) ** 2, 0.0))  # the sine of the ray grazing the sea
    sine = np.maximum(np.asarray(sine_elevation, np.float64), tangent)
    s, z = _ray_heights(sine, origin_altitude_m, radius_m, column.top_m, steps)
    u = _equivalent_range_m(column, s, z)
    tau = path.transmittance(u) * np.exp(-rest_per_m * u)
    emitted = (_column_band_radiance(column.temperature_k(0.5 * (z[:, 1:] + z[:, :-1]))) * -np.diff(tau, axis=1)).sum(1)
    return emitted, tau[:, -1]


def rest_extinction_per_m(column: AirColumn, path: "LwirPath", radius_m: float, zenith_radiance: float) -> float:
    """The grey extinction per equivalent metre of what the continuum leaves out of the
    band (the band edges' water lines, CO2 beyond 13 um, ozone) that makes the clear
    zenith seen from the sea ``zenith_radiance``: 0 where the continuum alone is as warm;
    at most 1e-2 /m (opaque, the air's radiance)."""
    from scipy.optimize import brentq

    def excess(rest):
        return clear_sky_radiance(np.array([1.0]), column, path, 0.0, radius_m, rest)[0][0] - zenith_radiance

    if excess(0.0) >= 0.0:
        return 0.0
    if excess(1e-2) <= 0.0:
        return 1e-2
    return float(brentq(excess, 0.0, 1e-2, xtol=1e-12, rtol=1e-10))


SKY_NODES = 1025  # the table's sines, from the grazing ray's to 1: 0.056 deg apart at the horizon


@dataclass(frozen=True, eq=False)
class SkyTable:
    """The clear sky's radiance (W m^-2 sr^-1) seen from one height, by the sine of the
    ray's elevation: ``radiance`` (N,) at sines ``sine0 + i step`` up to 1 (``sine0``
    the grazing ray's, below 0 above the sea); below ``sine0`` the first value.
    ``rest_per_m`` the grey extinction of what the continuum leaves out (per equivalent metre)."""

    sine0: float
    step: float
    radiance: np.ndarray
    rest_per_m: float = 0.0

    def radiance_at(self, sine):
        """The clear sky at sines of elevation, linear between the nodes."""
        x = (np.asarray(sine, np.float64) - self.sine0) / self.step
        return np.interp(x, np.arange(self.radiance.size), self.radiance)


def clear_sky_table(column: AirColumn, path: "LwirPath", origin_altitude_m: float, radius_m: float,
                    zenith_radiance: float | None = None) -> SkyTable:
    """:func:`clear_sky_radiance` at SKY_NODES sines from the grazing ray's to 1, the rest
    of the band's absorbers making the sea level's zenith ``zenith_radiance``
    (:func:`rest_extinction_per_m`; none without one)."""
    rest = 0.0 if zenith_radiance is None else rest_extinction_per_m(column, path, radius_m, zenith_radiance)
    r0 = radius_m + origin_altitude_m
    sine0 = -math.sqrt(max(1.0 - (radius_m / r0) ** 2, 0.0))
    sines = np.linspace(sine0, 1.0, SKY_NODES)
    radiance, _ = clear_sky_radiance(sines, column, path, origin_altitude_m, radius_m, rest)
    return SkyTable(float(sine0), float(sines[1] - sines[0]), radiance, rest)


@njit(cache=True, inline="always")
def sky_lookup(radiance, sine0, step, sine):
    """:meth:`SkyTable.radiance_at` for one sine, for the kernels."""
    x = (sine - sine0) / step
    if x <= 0.0:
        return radiance[0]
    i = int(x)
    if i >= radiance.size - 1:
        return radiance[radiance.size - 1]
    f = x - i
    return radiance[i] * (1.0 - f) + radiance[i + 1] * f
