"""Thermal (LWIR, 8-14 um) frames of a sea scene: 16-bit raw counts like a FLIR Tau2.

Radiance: each wave facet emits epsilon(theta) B(T_sea) and reflects (1 - epsilon) of
the sky in its mirror direction (Fresnel with water's complex LWIR index 1.22 + 0.05i,
so the emissivity falls off towards grazing views). The reflected sky is either clear
(cold at the zenith, rising to the air's radiance at the horizon: the same humid air as
the path, :func:`seacam.sim.atmosphere.clear_sky_table`) or broken cloud (warm), seen through
the wave slopes: the two modes of thesis chapter 6 ("the radiance reflected from the
sky, and the heat emitted from the sea"). Objects are warmer than the sea per class and
part (a person's head ~15 K, a boat's engine ~25 K). Sea, objects and land are seen
through the air (:mod:`seacam.sim.atmosphere`: tau L + (1 - tau) L_air over each one's
range, the sea's along the curved earth), so the far sea blends into the air's radiance,
which the clear sky just above the horizon also nears (its grazing path is ~100 km of sea
air). The camera adds a fixed
low-frequency pattern across the frame (thesis figure 6.3), an offset that drifts and
jumps back at each flat-field correction (FFC), and temporal noise (NETD).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from numba import njit

from seacam.geometry.earth import effective_radius_m, horizon_distance_m
from seacam.sim.atmosphere import (
    _LUT_L,
    _LUT_T,
    SKY_NODES,
    LwirPath,
    SkyTable,
    band_radiance,
    path_transmittance,
    sea_range_m,
    sky_lookup,
    through_air,
)
from seacam.sim.coast import draw_land
from seacam.sim.frame import (
    LABELS,
    _sky_is_up,
    composite,
    frame_geometry,
    motion_path_px,
    object_views,
    sea_labels,
)
from seacam.sim.scene import ICE_CLASSES, OBJECT_EMISSIVITY, SeaScene
from seacam.sim.shading import (
    SAFE_FASTMATH,
    bilinear_wrap,
    fresnel_lut,
    max_footprint_m,
    mirror,
    row_rays,
    sea_cover,
    sea_hit,
    wave_sample_row,
    wave_tiles,
)
from seacam.sim.visible import RenderedFrame
from seacam.sim.waves import unresolved_slope_variance

__all__ = ["band_radiance", "render_thermal", "thermal_radiance", "ThermalRadiance", "ThermalCamera",
           "fixed_pattern", "object_reflected_sky", "OBJECT_EMISSIVITY", "CLOUD_STEP_PX", "cloud_threshold",
           "scene_cloud_threshold"]

_WATER_LWIR_LUT = fresnel_lut(1.22, 0.05)  # reflectance of water at 10 um (Hale & Querry)
ROUGH_ELEVATIONS = 181  # view elevations 0, 0.5, ..., 90 deg above the mean surface
ROUGH_MAX_VARIANCE, ROUGH_VARIANCES = 0.12, 25  # unresolved mean-square slope 0 ... 0.12
# the broken cloud reflected by the sea is computed every CLOUD_STEP_PX-th pixel of a row and
# linear between: it follows the long waves' slopes, smooth over many pixels (error: docs/sim.md)
CLOUD_STEP_PX = 4
CLOUD_REFINE = 0.02  # ... unless the cover changes by more between two nodes (a cloud's edge): then every pixel


@lru_cache(maxsize=1)
def _rough_sea_weights(nodes: int = 48):
    """The sky-independent part of :func:`rough_sea_lut`: by unresolved variance and view
    elevation, the effective emissivity (V, E), the reflectance-weighted share of the
    facets whose mirror ray meets the sea again (V, E), and of those whose mirror ray
    goes up, its linear-interpolation weights on the sea-level sky table's sines
    i / (SKY_NODES - 1) (V, E, SKY_NODES): a new sky is then one matrix product."""
    x, w = np.polynomial.hermite.hermgauss(nodes)
    sx, sy = np.meshgrid(x, x, indexing="ij")
    weight = (w[:, None] * w[None, :]).ravel() / math.pi
    sx, sy = sx.ravel(), sy.ravel()
    elevation = np.radians(np.linspace(0.0, 90.0, ROUGH_ELEVATIONS))[:, None]
    d = np.stack([np.cos(elevation), np.zeros_like(elevation), np.sin(elevation)])  # (3, E, 1) looking down
    emissivity = np.empty((ROUGH_VARIANCES, ROUGH_ELEVATIONS))
    to_sea = np.empty((ROUGH_VARIANCES, ROUGH_ELEVATIONS))
    to_sky = np.zeros((ROUGH_VARIANCES, ROUGH_ELEVATIONS, SKY_NODES))
    last = SKY_NODES - 1
    rows = np.broadcast_to(np.arange(ROUGH_ELEVATIONS)[:, None] * SKY_NODES, (ROUGH_ELEVATIONS, len(weight)))
    for i, variance in enumerate(np.linspace(0.0, ROUGH_MAX_VARIANCE, ROUGH_VARIANCES)):
        scale = math.sqrt(variance)  # per axis: variance / 2 = scale^2 / 2, the Hermite weight
        gx, gy = scale * sx[None, :], scale * sy[None, :]
        norm = np.sqrt(1.0 + gx * gx + gy * gy)
        n = np.stack([-gx / norm, -gy / norm, -1.0 / norm])  # upward facet normals, (3, 1, N)
        cos_i = -(d * n).sum(axis=0)  # (E, N)
        seen = np.clip(cos_i, 0.0, None) * norm * weight[None, :]
        seen[:, 0] += 1e-300  # never divide by zero at 0 deg
        seen /= seen.sum(axis=1, keepdims=True)
        reflect = np.interp(np.clip(cos_i, 0.0, 1.0), np.linspace(0.0, 1.0, len(_WATER_LWIR_LUT)), _WATER_LWIR_LUT)
        up = -(d[2] + 2.0 * cos_i * n[2])  # the mirror ray's sine elevation
        emissivity[i] = ((1.0 - reflect) * seen).sum(axis=1)
        share = reflect * seen
        to_sea[i] = np.where(up > 0.0, 0.0, share).sum(axis=1)
        at = np.clip(up, 0.0, 1.0) * last
        j = np.minimum(at.astype(np.int64), last - 1)
        f = at - j
        upward = np.where(up > 0.0, share, 0.0)
        to_sky[i] = (np.bincount((rows + j).ravel(), (upward * (1.0 - f)).ravel(), to_sky[i].size)
                     + np.bincount((rows + j + 1).ravel(), (upward * f).ravel(), to_sky[i].size)
                     ).reshape(ROUGH_ELEVATIONS, SKY_NODES)
    return emissivity, to_sea, to_sky


@lru_cache(maxsize=8)
def rough_sea_lut(sea_l: float, sky: SkyTable):
    """The sea's LWIR emissivity and reflected clear sky, averaged over the facets a
    pixel sees: (2, ROUGH_VARIANCES, ROUGH_ELEVATIONS) float64, [0] the effective
    emissivity, [1] the effective reflected clear-sky radiance (W m^-2 sr^-1), by
    unresolved mean-square slope (0 ... ROUGH_MAX_VARIANCE) and view elevation above the
    mean surface (0 ... 90 deg).

    Facet slopes are Cox & Munk's isotropic Gaussian (Gauss-Hermite quadrature); each
    facet counts by its area projected on the view (cos of its incidence over its
    normal's vertical, zero when it faces away), emits 1 - Fresnel(1.22 + 0.05i) and
    reflects the clear sky seen from the sea, ``sky``, in its mirror direction (a mirror
    ray going down meets the sea again, which emits B(T_sea)). This is Masuda et al.'s
    (1988) rough-sea emissivity: it stays high towards grazing views where a flat sea's
    drops, and it is what a pixel covering many waves records (thesis ch. 6: emitted
    heat plus reflected sky).
    """
    emissivity, to_sea, to_sky = _rough_sea_weights()
    sky_l = sky.radiance_at(np.linspace(0.0, 1.0, SKY_NODES))  # the table itself where it is the sea level's
    out = np.stack([emissivity, to_sky @ sky_l + to_sea * sea_l])
    out[:, :, 0] = out[:, :, 1]  # a ray along the surface: the limit
    return out


ROUGH_SINES = 1025  # the kernels' copy of the look-up: view elevations by their sine 0, 1/1024, ..., 1


@lru_cache(maxsize=8)
def rough_sea_lut_by_sine(sea_l: float, sky: SkyTable) -> np.ndarray:
    """:func:`rough_sea_lut` resampled to even steps of the view elevation's sine,
    (2, ROUGH_VARIANCES, ROUGH_SINES): the kernels index it by the incidence cosine
    directly (no arcsine a pixel). Near nadir the look-up is flat in elevation, so it is
    linear in the sine there; towards grazing a step of the sine is 0.06 deg."""
    lut = rough_sea_lut(sea_l, sky)
    elevation_deg = np.linspace(0.0, 90.0, ROUGH_ELEVATIONS)
    at = np.degrees(np.arcsin(np.linspace(0.0, 1.0, ROUGH_SINES)))
    out = np.empty((2, ROUGH_VARIANCES, ROUGH_SINES))
    for q in range(2):
        for i in range(ROUGH_VARIANCES):
            out[q, i] = np.interp(at, elevation_deg, lut[q, i])
    return out


@njit(cache=True, inline="always")
def _rough(lut, variance, sin_e):
    """(emissivity, reflected clear sky) of :func:`rough_sea_lut_by_sine`, bilinear at an
    unresolved variance and the sine of the view elevation."""
    x = min(max(variance / ROUGH_MAX_VARIANCE, 0.0), 1.0) * (lut.shape[1] - 1)
    y = min(max(sin_e, 0.0), 1.0) * (lut.shape[2] - 1)
    i, j = min(int(x), lut.shape[1] - 2), min(int(y), lut.shape[2] - 2)
    fx, fy = x - i, y - j
    w00, w01, w10, w11 = (1 - fx) * (1 - fy), (1 - fx) * fy, fx * (1 - fy), fx * fy
    return (w00 * lut[0, i, j] + w01 * lut[0, i, j + 1] + w10 * lut[0, i + 1, j] + w11 * lut[0, i + 1, j + 1],
            w00 * lut[1, i, j] + w01 * lut[1, i, j + 1] + w10 * lut[1, i + 1, j] + w11 * lut[1, i + 1, j + 1])


def _cloud_tile(seed: int, n: int = 256) -> np.ndarray:
    """A periodic smooth random field, normalised to zero mean and unit std."""
    rng = np.random.default_rng([seed, 3571])
    white = rng.standard_normal((n, n))
    k = np.fft.fftfreq(n)
    kk = np.hypot(*np.meshgrid(k, k, indexing="ij"))
    field = np.fft.ifft2(np.fft.fft2(white) * np.exp(-(kk * n / 6.0) ** 2)).real
    return ((field - field.mean()) / field.std()).astype(np.float32)


def cloud_threshold(cloud_tile: np.ndarray, fraction: float) -> float:
    """The level of the cloud tile (:func:`_cloud_tile`) that ``fraction`` (0 < f < 1) of
    its cells exceed: its (1 - fraction) quantile, numpy's linear rule (a partition of the
    tile's cells, ~1-3 ms: :class:`~seacam.sim.render.SceneRenderer` finds it once a scene)."""
    return float(np.quantile(np.asarray(cloud_tile), 1.0 - fraction))


@njit(cache=True, inline="always")
def _cloud_cover(rn, re, rd, base_n, base_e, cloud_tile, cloud_cell, cloud_height, cloud_threshold, cloud_fraction):
    """Fraction of broken cloud along a direction leaving (base_n, base_e) (0: a clear sky).

    Towards the horizon (below ~11 deg) single clouds blend into their mean cover: a
    pixel's line of sight there sweeps more cloud than one cloud.
    """
    if cloud_threshold > 50.0:
        return 0.0
    up = max(-rd, 0.02)
    s = cloud_height / up
    value = bilinear_wrap(cloud_tile, (base_e + s * re) / cloud_cell, (base_n + s * rn) / cloud_cell)
    cover = min(max((value - cloud_threshold) / 0.15, 0.0), 1.0)
    sharp = min(max((up - 0.05) / 0.15, 0.0), 1.0)
    return cloud_fraction + (cover - cloud_fraction) * sharp


@njit(cache=True, inline="always")
def _sky_radiance(rn, re, rd, base_n, base_e, sky_l, sky_sine0, sky_step, cloud_l, cloud_tile, cloud_cell,
                  cloud_height, cloud_threshold, cloud_fraction):
    """LWIR sky radiance along a direction leaving (base_n, base_e): the clear sky seen
    from there (``sky_l`` by the sine of the elevation from ``sky_sine0`` every
    ``sky_step``, :class:`~seacam.sim.atmosphere.SkyTable`) and the cloud base by their cover."""
    clear = sky_lookup(sky_l, sky_sine0, sky_step, -rd)
    cover = _cloud_cover(rn, re, rd, base_n, base_e, cloud_tile, cloud_cell, cloud_height, cloud_threshold,
                         cloud_fraction)
    return clear * (1.0 - cover) + cloud_l * cover


@njit(cache=True, fastmath=SAFE_FASTMATH)
def _shade(out, rough, rays, step, horizon_v, sky_up, all_sea, cam_n, cam_e, altitude, max_distance, fpx,
           tiles, coarse, mips, mip_variances, cells, variances, slope_total, sea_l, sky_l, sky_sine0, sky_step, air_l,
           cloud_l, cloud_tile, cloud_cell, cloud_height, cloud_threshold, cloud_fraction, path_tau, path_step,
           earth_radius, cloud_step):
    """Per pixel: sky (the clear sky seen from the camera, ``sky_l``), or the sea seen
    through the air (the band's transmission
    ``path_tau`` tabulated every ``path_step`` m, :class:`~seacam.sim.atmosphere.LwirPath`,
    at the ray's range r to the curved sea of ``earth_radius``, the air's own radiance
    filling the rest). The sea's radiance is the average over the pixel's footprint: the
    waves the footprint resolves tilt the local mean surface, the slopes it does not
    resolve (Cox-Munk total less the resolved) enter through the rough-surface look-up, so
    a far pixel covering many waves is as smooth as the sea's mean and its value does not
    jump where a wave tile fades out. The broken cloud in the long waves' mirror direction
    is computed every ``cloud_step``-th pixel of a row (and the row's last) and linear
    between, except across a cloud's edge (the cover changing by more than CLOUD_REFINE
    between two of those pixels): there at every pixel."""
    height, width = out.shape
    # one row at a time: the row's rays (the coarse grid's two rows blended once) and sea
    # points, the wave samples tile by tile (wave_sample_row), the reflected cloud, then
    # each pixel's radiance in one pass
    dn, de, dd, cover = np.empty(width), np.empty(width), np.empty(width), np.empty(width)
    north, east, footprint = np.empty(width), np.empty(width), np.empty(width)
    no_heights = np.empty(0)  # the heights do not enter the radiance: not fetched
    sn, se, resolved, sn0, se0 = np.empty(width), np.empty(width), np.empty(width), np.empty(width), np.empty(width)
    cloud = np.zeros(width)
    clouds = cloud_threshold < 50.0
    for v in range(height):
        row_rays(rays, step, v, dn, de, dd)
        sea_pixels = 0
        for u in range(width):
            cover[u] = sea_cover(horizon_v, sky_up, all_sea, u, v)
            t = sea_hit(dd[u], altitude, max_distance)
            north[u], east[u] = cam_n + t * dn[u], cam_e + t * de[u]
            # the footprint along the line of sight, t / (f sin e): the slopes along it are what
            # tilt the view elevation (across it only to second order), and it averages them;
            # a sky pixel's waves are not used: the cheapest footprint
            footprint[u] = t / (fpx * max(dd[u], 1e-4)) if cover[u] > 0.0 else 0.0
            sea_pixels += cover[u] > 0.0
        if sea_pixels:
            wave_sample_row(tiles, coarse, mips, mip_variances, cells, variances, north, east, footprint,
                            no_heights, sn, se, resolved, sn0, se0)
        if sea_pixels and clouds:
            # broken cloud in the mirror direction of the long waves, at the coarse nodes of the row
            u = 0
            while True:
                _, rn, re, rd, _, _, _ = mirror(dn[u], de[u], dd[u], sn0[u], se0[u])
                cloud[u] = _cloud_cover(rn, re, rd, north[u], east[u], cloud_tile, cloud_cell, cloud_height,
                                        cloud_threshold, cloud_fraction)
                if u == width - 1:
                    break
                u = min(u + cloud_step, width - 1)
            for u0 in range(0, width - 1, cloud_step):
                u1 = min(u0 + cloud_step, width - 1)
                exact = abs(cloud[u1] - cloud[u0]) > CLOUD_REFINE  # a cloud's edge between: every pixel
                for u in range(u0 + 1, u1):
                    if exact:
                        _, rn, re, rd, _, _, _ = mirror(dn[u], de[u], dd[u], sn0[u], se0[u])
                        cloud[u] = _cloud_cover(rn, re, rd, north[u], east[u], cloud_tile, cloud_cell,
                                                cloud_height, cloud_threshold, cloud_fraction)
                    else:
                        cloud[u] = cloud[u0] + (u - u0) / (u1 - u0) * (cloud[u1] - cloud[u0])
        for u in range(width):
            cover_u = cover[u]
            sky = 0.0
            if cover_u < 1.0:
                sky = _sky_radiance(dn[u], de[u], dd[u], cam_n, cam_e, sky_l, sky_sine0, sky_step, cloud_l,
                                    cloud_tile, cloud_cell, cloud_height + altitude, cloud_threshold, cloud_fraction)
            if cover_u <= 0.0:
                out[v, u] = sky
                continue
            # the sea's own radiance, emitted and reflected (broken cloud replaces that much of
            # the clear sky; cloud is all zero without clouds), through the air of its range
            cos_i = mirror(dn[u], de[u], dd[u], sn[u], se[u])[0]
            emissivity, reflected = _rough(rough, max(slope_total - resolved[u], 0.0), cos_i)
            reflected += cloud[u] * ((1.0 - emissivity) * cloud_l - reflected)
            transmission = path_transmittance(path_tau, path_step, sea_range_m(dd[u], altitude, earth_radius))
            sea = (emissivity * sea_l + reflected) * transmission + air_l * (1.0 - transmission)
            out[v, u] = cover_u * sea + (1.0 - cover_u) * sky


def object_reflected_sky(ray_ned, foot_ned, sky: SkyTable, cloud_l: float, cloud_tile, cloud_cell: float,
                         cloud_height: float, cloud_threshold: float, cloud_fraction: float) -> float:
    """The sky an object's surface reflects (W m^-2 sr^-1), as the sea's is found: the line
    of sight (unit ``ray_ned``, camera to object) mirrored in a level surface at the
    object's foot (``foot_ned``), the clear sky seen from the sea (``sky``) at that
    direction's elevation and the broken cloud above the foot along it (the sea's
    :func:`_cloud_cover`; a threshold above 50: no clouds)."""
    dn, de, dd = (float(x) for x in ray_ned)
    clear = float(sky.radiance_at(dd))  # the mirror ray rises as steeply as the line of sight falls
    cover = _cloud_cover(dn, de, -dd, float(foot_ned[0]), float(foot_ned[1]), cloud_tile, cloud_cell, cloud_height,
                         cloud_threshold, cloud_fraction)
    return clear * (1.0 - cover) + cloud_l * cover


def fixed_pattern(width: int, height: int, seed: int) -> np.ndarray:
    """The camera's fixed low-frequency pattern (H, W), zero mean, peak-to-peak 2: a
    vignetting-like radial term with an off-centre tilt, as in thesis figure 6.3."""
    rng = np.random.default_rng([seed, 6661])
    x = (np.arange(width) - width / 2) / (width / 2)
    y = (np.arange(height) - height / 2) / (width / 2)
    xx, yy = np.meshgrid(x, y)
    cx, cy = rng.uniform(-0.3, 0.3, 2)
    radial = -((xx - cx) ** 2 + (yy - cy) ** 2)
    tilt = rng.uniform(-0.5, 0.5, 3)
    pattern = radial + tilt[0] * xx + tilt[1] * yy + tilt[2] * xx * yy
    pattern -= pattern.mean()
    return (2.0 * pattern / np.ptp(pattern)).astype(np.float32)


@dataclass(frozen=True)
class ThermalCamera:
    """How radiance becomes counts: ``counts_per_k`` at the sea's temperature around
    ``offset_counts``; the fixed pattern's amplitude and the FFC drift in kelvin."""

    counts_per_k: float
    offset_counts: float = 8192.0
    fixed_pattern_k: float = 0.6
    ffc_interval_s: float = 90.0
    drift_k_per_ffc: float = 0.8
    netd_k: float = 0.05

    def offset_k(self, time_s: float, seed: int) -> float:
        """The offset, kelvin: a drift since the last FFC plus that FFC's residual."""
        if self.ffc_interval_s <= 0:
            return 0.0
        index = int(time_s // self.ffc_interval_s)
        since = time_s - index * self.ffc_interval_s
        residual = np.random.default_rng([seed, 4409, index]).normal(0.0, 0.15)
        return float(residual + self.drift_k_per_ffc * since / self.ffc_interval_s)


@dataclass
class ThermalRadiance:
    """A thermal frame before the camera: band radiance (H, W) float32, W m^-2 sr^-1, the
    labels, the posed camera, the objects' views and coverage, the horizon rows, the sea's
    temperature (K) and radiance, the air's radiance, the air path, and the clear sky seen
    from the camera and from the sea."""

    radiance: np.ndarray
    labels: np.ndarray
    camera: object
    time_s: float
    views: list
    coverage: list
    horizon_v: np.ndarray
    sea_temperature_k: float
    sea_radiance: float
    air_radiance: float
    path: LwirPath
    sky_from_camera: SkyTable
    sky_from_sea: SkyTable


def scene_cloud_threshold(scene: SeaScene, clouds: np.ndarray) -> float:
    """The kernel's cloud threshold for the scene's cloud fraction on tile ``clouds``:
    100 (above any cell: a clear sky) at fraction 0, -100 (overcast) at 1, else
    :func:`cloud_threshold`."""
    fraction = scene.sky.cloud_fraction
    return 100.0 if fraction <= 0 else (-100.0 if fraction >= 1 else cloud_threshold(clouds, fraction))


def thermal_radiance(scene: SeaScene, index: int, waves, clouds: np.ndarray | None = None,
                     cloud_step_px: int = CLOUD_STEP_PX, threshold: float | None = None) -> ThermalRadiance:
    """Frame ``index``'s scene radiance: sea, sky, objects and land, each seen through the
    air; ``cloud_step_px`` 1 computes the reflected broken cloud at every pixel;
    ``threshold``: :func:`scene_cloud_threshold` of ``clouds`` when the caller holds it
    (None: found here)."""
    time_s = scene.frame_time_s(index)
    camera = scene.camera_at(time_s, index)
    k = camera.intrinsics
    geometry = frame_geometry(camera, step=8)
    max_distance = horizon_distance_m(geometry.altitude_m, camera.radius_m, camera.refraction)
    tiles, coarse, mips, mip_variances, cells, variances = wave_tiles(
        waves, time_s, max_footprint_m(geometry.rays_coarse, geometry.altitude_m, max_distance, float(k.fy)))
    t_sea = scene.sea.temperature_c + 273.15
    sea_l = float(np.interp(t_sea, _LUT_T, _LUT_L))
    t_air = scene.air_temperature_c + 273.15
    air_l = float(np.interp(t_air, _LUT_T, _LUT_L))  # the path's emission
    radius = effective_radius_m(camera.radius_m, camera.refraction)
    sky_sea = scene.lwir_sky(0.0, radius)  # what the waves reflect
    # what the camera sees above the horizon (a frame near nadir has no sky: the sea's table)
    sky_camera = sky_sea if geometry.all_sea else scene.lwir_sky(geometry.altitude_m, radius)
    cloud_l = float(np.interp(scene.sky.cloud_temperature_c + 273.15, _LUT_T, _LUT_L))
    if clouds is None:
        clouds = _cloud_tile(scene.seed)
    fraction = scene.sky.cloud_fraction
    if threshold is None:
        threshold = scene_cloud_threshold(scene, clouds)
    cloud_cell, cloud_fraction = scene.sky.cloud_cell_m / 20.0, float(np.clip(fraction, 0.0, 1.0))
    radiance = np.empty((k.height, k.width), np.float32)
    path = scene.lwir_path
    _shade(radiance, rough_sea_lut_by_sine(sea_l, sky_sea), geometry.rays_coarse, float(geometry.step),
           geometry.horizon_v, _sky_is_up(geometry), geometry.all_sea, float(camera.position_ned[0]),
           float(camera.position_ned[1]), geometry.altitude_m, max_distance, float(k.fy), tiles, coarse,
           mips, mip_variances, cells, variances, unresolved_slope_variance(scene.sea.wind_speed_mps), sea_l,
           sky_camera.radiance, sky_camera.sine0, sky_camera.step, air_l, cloud_l, clouds,
           cloud_cell, scene.sky.cloud_height_m, threshold, cloud_fraction,
           path.tau, path.step_m, radius, int(cloud_step_px))
    labels = sea_labels(geometry)
    views = object_views(scene, camera, time_s, waves)
    views.sort(key=lambda view: -float(np.linalg.norm(view.foot_ned - camera.position_ned)))
    coverage = []
    for view in views:
        line = view.foot_ned - camera.position_ned
        distance = float(np.linalg.norm(line))
        reflected = object_reflected_sky(line / distance, view.foot_ned, sky_sea, cloud_l, clouds, cloud_cell,
                                         scene.sky.cloud_height_m, threshold, cloud_fraction)
        colours = [float(through_air(OBJECT_EMISSIVITY * float(np.interp(t_sea + p.delta_t_k, _LUT_T, _LUT_L))
                                     + (1.0 - OBJECT_EMISSIVITY) * reflected, distance, path, air_l))
                   for p in view.parts]
        label = LABELS["ice"] if view.obj.cls in ICE_CLASSES else LABELS["object"]
        coverage.append(composite(radiance, view, colours, k.width, k.height, labels, label, waves, camera))
    draw_land(scene, camera, radiance, labels, views, coverage, "thermal", radiance_of=band_radiance)  # hook: sim.coast
    return ThermalRadiance(radiance, labels, camera, time_s, views, coverage, geometry.horizon_v, t_sea, sea_l,
                           air_l, path, sky_camera, sky_sea)


def render_thermal(scene: SeaScene, index: int, waves, rng: np.random.Generator, motion: bool = True,
                   pattern: np.ndarray | None = None, clouds: np.ndarray | None = None,
                   threshold: float | None = None) -> RenderedFrame:
    """Frame ``index`` of a thermal scene: uint16 raw counts and its truth (``clouds`` and
    its ``threshold``, :func:`scene_cloud_threshold`: held by the caller, or None)."""
    seen = thermal_radiance(scene, index, waves, clouds, threshold=threshold)
    time_s, camera, t_sea, sea_l = seen.time_s, seen.camera, seen.sea_temperature_k, seen.sea_radiance
    k = camera.intrinsics
    model = ThermalCamera(counts_per_k=scene.counts_per_k, fixed_pattern_k=scene.fixed_pattern_k,
                          ffc_interval_s=scene.ffc_interval_s, netd_k=scene.netd_k)
    if pattern is None:
        pattern = fixed_pattern(k.width, k.height, scene.seed)
    dl_dt = float(np.interp(t_sea + 0.5, _LUT_T, _LUT_L) - np.interp(t_sea - 0.5, _LUT_T, _LUT_L))
    offset_k = model.offset_k(time_s, scene.seed)
    # counts, then their fraction of full scale, in place: offset + gain (kelvin from the sea's
    # radiance + FFC offset + fixed pattern), the same single-precision steps as one expression
    counts = seen.radiance
    counts -= sea_l
    counts /= dl_dt
    counts += offset_k
    counts += model.fixed_pattern_k * pattern
    counts *= model.counts_per_k
    counts += model.offset_counts
    full = 65535.0
    sensor = replace(scene.sensor, bit_depth=16, full_well_e=0.0, noise_draw="stream",
                     noise_std=min(model.netd_k * model.counts_per_k * 255.0 / full, 255.0))
    path = motion_path_px(scene, time_s, scene.sensor.exposure_s, mid=camera) if motion else None
    counts /= full
    raw = sensor.apply(counts, rng, motion_px=path)
    extra = {"offset_k": offset_k, "ffc_index": int(time_s // model.ffc_interval_s) if model.ffc_interval_s > 0 else 0,
             "sea_temperature_k": t_sea, "counts_per_k": model.counts_per_k, "offset_counts": model.offset_counts}
    return RenderedFrame(raw, seen.labels, camera, time_s, seen.views, seen.coverage, seen.horizon_v, path, extra)
