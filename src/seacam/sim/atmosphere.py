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
water-vapour lines, CO2 beyond 13 um) and the vapour's fall with height are not in.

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
           "path_transmittance", "sea_range_m"]

_C1, _C2 = 1.191042972e-16, 1.438776877e-2  # 2 h c^2 (W m^2 / sr), h c / k (m K)
_STANDARD_PRESSURE_HPA = 1013.25
_FOREIGN_BROADENING = 0.002  # Roberts et al.'s gamma: N2/O2 broaden the continuum 500x less than H2O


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
