"""Visible RGB frames of a sea scene (8 bit).

Sky: a gradient from the horizon's colour to the zenith's with the sun's halo. Sea
(below geometry's dipped, refracted horizon): each pixel's wave facet (FFT slopes,
:mod:`seacam.sim.waves`) reflects the sky by Fresnel (n = 1.34) and shows the water's
body colour, brighter in green and blue than red (thesis 5.3); sun glint from the
unresolved slopes' Cox-Munk distribution; whitecaps on the highest crests covering
Monahan's fraction for the wind; Koschmieder haze with distance. Objects are drawn with
their exact pixel coverage; ice bright with darker wet edges. The linear radiance goes
through a gamma-1/2 tone curve, then :class:`~seacam.sim.sensor.SensorModel`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numba import njit
from scipy.special import ndtri

from seacam.geometry.earth import horizon_distance_m
from seacam.sim.coast import draw_land
from seacam.sim.frame import (
    LABELS,
    composite,
    frame_geometry,
    motion_path_px,
    object_views,
    sea_labels,
)
from seacam.sim.scene import ICE_CLASSES, SeaScene
from seacam.sim.shading import (
    SAFE_FASTMATH,
    fresnel_lut,
    lut_reflectance,
    max_footprint_m,
    mirror,
    row_rays,
    sea_cover,
    sea_hit,
    wave_sample_row,
    wave_tiles,
)
from seacam.sim.sun import sun_direction_ned
from seacam.sim.waves import unresolved_slope_variance, whitecap_fraction

__all__ = ["render_visible", "WATER_RGB"]

WATER_RGB = np.array([0.012, 0.045, 0.06])  # upwelling body colour under full sun, linear
_WATER_LUT = fresnel_lut(1.34)
CHUNK = 256  # pixels of a row shaded together (see _shade)
FOAM_RGB = np.array([0.75, 0.78, 0.8])
SUN_RGB = np.array([1.0, 0.95, 0.85])


@njit(cache=True, inline="always")
def _sky(dn, de, dd, zenith, horizon, sun, out):
    """Linear RGB of the sky along a unit ray: the horizon's colour blending into the
    zenith's over the first ~7 deg up, and the sun's halo."""
    up = -dd
    w = 1.0 - math.exp(-max(up, 0.0) / 0.12)
    cs = dn * sun[0] + de * sun[1] + dd * sun[2]
    halo = 0.0
    if cs > 0.6:
        halo = 0.35 * math.exp((cs - 1.0) / 0.004) + 0.08 * math.exp((cs - 1.0) / 0.08)
    for c in range(3):
        base = horizon[c] * (1.0 - w) + zenith[c] * w  # below the horizontal: the horizon's colour
        out[c] = base + halo * (1.0 if c == 0 else (0.97 if c == 1 else 0.9))


@njit(cache=True, fastmath=SAFE_FASTMATH)
def _shade(out, lut, rays, step, horizon_v, sky_up, all_sea, cam_n, cam_e, altitude, max_distance, fpx,
           tiles, pyramid, long_slopes, mip_variances, cells, variances, slope_total, zenith, horizon, sun, sun_irr,
           water, foam_rgb, foam_threshold, foam_soft, extinction, haze):
    """Linear RGB of every pixel into ``out`` (H, W, 3): the sky along its ray, the sea
    where the pixel is below the horizon (a pixel across it: both by its cover). A row at
    a time: the rays, sky and sea points, then the waves its pixels see
    (:func:`~seacam.sim.shading.wave_sample_row`), then the sea's shading."""
    height, width = out.shape[0], out.shape[1]
    # a row in pieces of CHUNK pixels: the pieces' arrays stay in the L1 cache between
    # the passes (a whole 4K row's would not, and would push the wave tiles out of L2)
    ray_n, ray_e, ray_d = np.empty(width), np.empty(width), np.empty(width)
    sky = np.empty((CHUNK, 3))
    refl = np.empty(3)
    cover, dist = np.empty(CHUNK), np.empty(CHUNK)
    north, east, footprint = np.empty(CHUNK), np.empty(CHUNK), np.empty(CHUNK)
    h0, sn, se, resolved = np.empty(CHUNK), np.empty(CHUNK), np.empty(CHUNK), np.empty(CHUNK)
    no_long = np.empty(0)
    for v in range(height):
        row_rays(rays, step, v, ray_n, ray_e, ray_d)
        for start in range(0, width, CHUNK):
            m = min(CHUNK, width - start)
            dn, de, dd = ray_n[start:start + m], ray_e[start:start + m], ray_d[start:start + m]
            sea_pixels = 0
            for k in range(m):
                cover[k] = sea_cover(horizon_v, sky_up, all_sea, start + k, v)
                if cover[k] < 1.0:  # a pixel all sea shows none of the sky along its own ray
                    _sky(dn[k], de[k], dd[k], zenith, horizon, sun, sky[k])
                t = sea_hit(dd[k], altitude, max_distance)
                dist[k] = t
                north[k], east[k] = cam_n + t * dn[k], cam_e + t * de[k]
                # the footprint (geometric mean of along and across the line of sight); a sky
                # pixel's waves are not wanted (negative: skipped)
                footprint[k] = t / (fpx * math.sqrt(max(dd[k], 1e-4))) if cover[k] > 0.0 else -1.0
                sea_pixels += cover[k] > 0.0
            if sea_pixels:
                wave_sample_row(tiles, pyramid, long_slopes, mip_variances, cells, variances, north[:m], east[:m],
                                footprint[:m], h0, sn, se, resolved, no_long, no_long)
            for k in range(m):
                u = start + k
                cover_u = cover[k]
                if cover_u <= 0.0:
                    for c in range(3):
                        out[v, u, c] = sky[k, c]
                    continue
                sigma2 = max(slope_total - resolved[k], 0.002)
                cos_i, rn, re, rd, nn, ne, nd = mirror(dn[k], de[k], dd[k], sn[k], se[k])
                reflectance = lut_reflectance(lut, cos_i)
                _sky(rn, re, rd, zenith, horizon, sun, refl)
                # glint: the unresolved facets that mirror the sun into the camera (Cox & Munk)
                hn, he, hd = sun[0] - dn[k], sun[1] - de[k], sun[2] - dd[k]
                hnorm = math.sqrt(hn * hn + he * he + hd * hd)
                hn, he, hd = hn / hnorm, he / hnorm, hd / hnorm
                ch = hn * nn + he * ne + hd * nd
                glint = 0.0
                tan2 = (1.0 - ch * ch) / (ch * ch) if ch > 0.05 else 1e9
                if sun_irr > 0.0 and tan2 < 40.0 * sigma2:  # beyond, the facets' density is below exp(-40)
                    p = math.exp(-tan2 / sigma2) / (math.pi * sigma2)
                    cos_sun = hn * sun[0] + he * sun[1] + hd * sun[2]
                    glint = min(sun_irr * lut_reflectance(lut, cos_sun) * p / (4.0 * cos_i * ch ** 4)
                                * 0.05, 4.0)
                foam = 0.0
                if foam_soft > 0.0:
                    foam = min(max((h0[k] - foam_threshold) / foam_soft, 0.0), 1.0)
                transmission = math.exp(-extinction * dist[k])
                for c in range(3):
                    sea = reflectance * refl[c] + (1.0 - reflectance) * water[c] + glint
                    sea = sea * (1.0 - foam) + foam * foam_rgb[c]
                    sea = sea * transmission + haze[c] * (1.0 - transmission)
                    out[v, u, c] = sea if cover_u >= 1.0 else cover_u * sea + (1.0 - cover_u) * sky[k, c]


@dataclass
class RenderedFrame:
    """An image and what is true about it."""

    image: np.ndarray
    labels: np.ndarray  # (H, W) uint8, LABELS
    camera: object
    time_s: float
    views: list
    coverage: list  # per view: (row0, col0, coverage window)
    horizon_v: np.ndarray
    motion_px: np.ndarray | None
    extra: dict


def _tone(linear: np.ndarray) -> np.ndarray:
    """The camera's tone curve: gamma 1/2 (near sRGB's 1/2.2, and a square root is cheap)
    of linear radiance clipped to [0, 1], in place ((H, W, 3) float32)."""
    _tone_flat(linear.reshape(-1))
    return linear


@njit(cache=True)
def _tone_flat(values):
    """values = sqrt(clip(values, 0, 1)) in one pass (float32: the square root correctly
    rounded as numpy's; a clip and a square root apart were two passes over 100 MB)."""
    zero, one = np.float32(0.0), np.float32(1.0)
    for i in range(values.shape[0]):
        values[i] = np.sqrt(min(max(values[i], zero), one))


def render_visible(scene: SeaScene, index: int, waves, rng: np.random.Generator, motion: bool = True) -> RenderedFrame:
    """Frame ``index`` of a visible scene."""
    time_s = scene.frame_time_s(index)
    camera = scene.camera_at(time_s, index)
    k = camera.intrinsics
    geometry = frame_geometry(camera)
    max_distance = horizon_distance_m(geometry.altitude_m, camera.radius_m, camera.refraction)
    # the levels as far as the footprint along the line of sight reads them: it bounds this
    # kernel's footprint (the geometric mean of along and across it) from above; the kernel
    # reads no long-wave slopes (they move the thermal sky's clouds): not computed
    tiles, pyramid, long_slopes, mip_variances, cells, variances = wave_tiles(
        waves, time_s, max_footprint_m(geometry.rays_coarse, geometry.altitude_m, max_distance, float(k.fy)),
        long_slopes=False)
    sun = sun_direction_ned(scene.sun_elevation_deg, scene.sun_azimuth_deg)
    sun_up = max(math.sin(math.radians(scene.sun_elevation_deg)), 0.0)
    light = 0.3 + 0.9 * sun_up
    sea = scene.sea
    wc = whitecap_fraction(sea.wind_speed_mps) if sea.whitecaps else 0.0
    n = tiles.shape[1]
    sigma_h = float(np.std(pyramid[:3 * n * n].reshape(n, n, 3)[:, :, 2]))  # the coarse tile's heights
    threshold = sigma_h * float(ndtri(1.0 - wc)) if wc > 0 else 0.0
    image = np.empty((k.height, k.width, 3), np.float32)
    from seacam.sim.frame import _sky_is_up

    _shade(image, _WATER_LUT, geometry.rays_coarse, float(geometry.step), geometry.horizon_v, _sky_is_up(geometry),
           geometry.all_sea, float(camera.position_ned[0]), float(camera.position_ned[1]), geometry.altitude_m,
           max_distance, float(k.fy), tiles, pyramid, long_slopes, mip_variances, cells, variances,
           unresolved_slope_variance(sea.wind_speed_mps),
           np.asarray(scene.sky.zenith_rgb, float), np.asarray(scene.sky.horizon_rgb, float), sun, sun_up,
           WATER_RGB * light, FOAM_RGB * light, threshold, 0.15 * sigma_h if wc > 0 else 0.0,
           3.912 / (scene.haze.visibility_km * 1000.0), np.asarray(_rgb(scene.haze.rgb), float))
    labels = sea_labels(geometry)
    views = object_views(scene, camera, time_s, waves)
    # far objects first, so that near ones cover them
    views.sort(key=lambda view: -float(np.linalg.norm(view.foot_ned - camera.position_ned)))
    coverage = []
    extinction = 3.912 / (scene.haze.visibility_km * 1000.0)
    haze = np.asarray(_rgb(scene.haze.rgb), np.float32)
    for view in views:
        distance = float(np.linalg.norm(view.foot_ned - camera.position_ned))
        transmission = math.exp(-extinction * distance)
        colours = [np.asarray(p.rgb) * light * transmission + haze * (1 - transmission) for p in view.parts]
        label = LABELS["ice"] if view.obj.cls in ICE_CLASSES else LABELS["object"]
        coverage.append(composite(image, view, colours, k.width, k.height, labels, label, waves, camera))
    draw_land(scene, camera, image, labels, views, coverage, "visible", light)  # hook: seacam.sim.coast
    # the frame's own camera is mid-exposure and mid-readout: not posed again
    path = motion_path_px(scene, time_s, scene.sensor.exposure_s, mid=camera) if motion else None
    shifts = (_rolling_shifts(scene, time_s, k.height, camera) if motion and scene.sensor.rolling_shutter_s > 0
              else None)
    raw = replace(scene.sensor, noise_draw="stream").apply(_tone(image), rng, motion_px=path, row_shift_px=shifts)
    return RenderedFrame(raw, labels, camera, time_s, views, coverage, geometry.horizon_v, path, {})


def _rgb(value):
    from seacam.sim.scene import COLOURS

    return COLOURS[value] if isinstance(value, str) else value


def _rolling_shifts(scene: SeaScene, time_s: float, height: int, camera) -> np.ndarray:
    """(H, 2) shifts of each row: the image displacement at its readout instant (``camera``:
    the scene's camera at ``time_s``, which the frame has posed)."""
    readout = scene.sensor.rolling_shutter_s
    path = motion_path_px(scene, time_s, readout, samples=9, mid=camera)
    if path is None:
        return None
    rows = np.linspace(0.0, 1.0, len(path))
    fraction = np.arange(height) / max(height - 1, 1)
    # the ideal image moved by d is seen at x + d: sample the ideal image at x - d
    return -np.column_stack([np.interp(fraction, rows, path[:, 0]), np.interp(fraction, rows, path[:, 1])])
