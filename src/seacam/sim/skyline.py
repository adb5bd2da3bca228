"""Photos of a DSM's skyline from a camera pose: terrain, sky, sea and haze, exact truth.

Method (fast and exact for any roll, pitch and lens distortion):

1. A panorama in (azimuth, elevation) covering the camera's field of view with a margin,
   at an angular step of ``SkylineScene.panorama_step_px`` times the pixel angle, is
   rendered "voxel-space" style: along each azimuth the DSM's drawn surface is marched
   outward on the exact geodesic (the profiles of :mod:`seacam.terrain.skyline_elements`
   and the ray march of :mod:`seacam.terrain.ray_march`, exact maxima of the bilinear
   surface) keeping the running maximum elevation angle; each rise of it reveals a band
   of elevations, which takes the radiance of the terrain there (shaded, textured, faded
   towards the haze colour with distance), the sea beyond the DSM's edge comes from the
   curved sea, and the sky (a gradient in elevation) lies above the final maximum. The
   sky/terrain boundary is antialiased exactly (coverage of the boundary's row).
2. Every image pixel's apparent line of sight (through the lens distortion, i.e. rays of
   the observed, distorted pixel positions) is computed on a coarse grid and interpolated
   (the map is smooth), turned into panorama coordinates, and the image is resampled
   from the panorama with ``cv2.remap``.
3. The true skyline per column is the panorama's own column maxima (= the skyline
   elements in those azimuths) projected with the true camera, sub-pixel.
4. The :class:`~seacam.sim.sensor.SensorModel` adds blur, noise and quantisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import cv2
import numpy as np
from numba import njit

from seacam.errors import BadInputError
from seacam.geometry import effective_radius_m
from seacam.geometry.camera import Camera
from seacam.sim.sensor import SensorModel
from seacam.terrain.dsm import Dsm
from seacam.terrain.ray_march import EXACT, HIDDEN_BEYOND, march_profile, new_rises
from seacam.terrain.skyline_elements import SkylineConfig, SkylineElements, elements_of_maxima, profile_nodes
from seacam.validate import in_range

__all__ = ["SkylineScene", "RenderedPhoto", "SkylineRenderer", "render_skyline_photo", "terrain_radiance_grid"]


@dataclass(frozen=True)
class SkylineScene:
    """What the world looks like. Brightnesses are scene radiance in [0, 1].

    haze_per_km: extinction coefficient; terrain at distance d keeps exp(-haze d) of its
        contrast against the haze (the sky's brightness at the horizon).
    sky_horizon_brightness, sky_zenith_brightness: the sky gradient, which approaches the
        zenith value with an e-folding elevation of ``sky_scale_deg``.
    terrain_brightness: mean albedo x light of terrain; ``shading`` the strength of the
        Lambertian sun shading (sun at ``sun_azimuth_deg``, ``sun_elevation_deg``);
        ``texture``: relative std of a per-cell texture (seeded by ``texture_seed``).
    sea_brightness: the sea.
    panorama_step_px: angular step of the internal panorama, in pixel angles (<= 0.5
        keeps the resampled skyline within ~0.05 px of the truth).
    """

    haze_per_km: float = 0.03
    sky_horizon_brightness: float = 0.82
    sky_zenith_brightness: float = 0.55
    sky_scale_deg: float = 15.0
    terrain_brightness: float = 0.32
    shading: float = 0.6
    sun_azimuth_deg: float = 200.0
    sun_elevation_deg: float = 25.0
    texture: float = 0.12
    texture_seed: int = 0
    sea_brightness: float = 0.2
    panorama_step_px: float = 0.5

    def __post_init__(self):
        in_range("haze_per_km", self.haze_per_km, 0.0, 10.0)
        for name in ("sky_horizon_brightness", "sky_zenith_brightness", "terrain_brightness",
                     "sea_brightness", "shading"):
            in_range(name, getattr(self, name), 0.0, 1.0)
        in_range("sky_scale_deg", self.sky_scale_deg, 0.1, 90.0)
        in_range("sun_elevation_deg", self.sun_elevation_deg, -90.0, 90.0)
        in_range("texture", self.texture, 0.0, 1.0)
        in_range("panorama_step_px", self.panorama_step_px, 0.05, 4.0)


@dataclass
class RenderedPhoto:
    """A rendered photo and its ground truth.

    image: (H, W) uint8 (or uint16 for bit depths > 8) grey.
    skyline_rows: (W,) true sub-pixel row of the skyline in each column (observed,
        distorted pixels; NaN where the skyline is outside the image).
    camera: the true camera (pose, and the lens distortion used to render).
    elements: the skyline elements along the panorama's azimuths (true azimuths).
    seconds: rendering time.
    """

    image: np.ndarray
    skyline_rows: np.ndarray
    camera: Camera
    elements: SkylineElements
    seconds: float = 0.0
    radiance: np.ndarray | None = field(default=None, repr=False)  # noise-free float image


# ------------------------------------------------------------------------ kernel
@njit(cache=True, inline="always")
def _bilinear_in_cell(grid, r0, c0, fr, fc):
    """Bilinear value of ``grid`` in cell (r0, c0) (corners r0..r0+1, c0..c0+1) at fractions
    (fr, fc) in [0, 1]: the cell the march took a height from, also on its far edges."""
    top = grid[r0, c0] + (grid[r0, c0 + 1] - grid[r0, c0]) * fc
    bottom = grid[r0 + 1, c0] + (grid[r0 + 1, c0 + 1] - grid[r0 + 1, c0]) * fc
    return top + (bottom - top) * fr


@njit(cache=True)
def _render_panorama(heights, block_max, radiance, node_row, node_col, node_dist, step, alt, radius, h_max,
                     tan_rows, el_rows, el_step, sky_rows, sea_rows, haze_per_m, haze_value, sea_value,
                     pano, out_ratio, out_dist, out_height, out_row, out_col, out_sea):
    """Fill ``pano`` (n_el, n_az; el index 0 = top) column by column: each rise of the
    column's profile (:func:`~seacam.terrain.ray_march.march_profile`, nearest first) takes
    the rows of elevation it reveals."""
    n = node_row.shape[0]
    n_el = tan_rows.shape[0]
    dip = math.atan(math.sqrt(alt * (2.0 * radius + alt)) / radius)
    group = 16  # columns rendered into a small buffer, then written to pano as a block
    col = np.empty((group, n_el), dtype=np.float32)
    rises = new_rises()
    for i in range(n):
        q = i % group
        n_rises, ended, rises = march_profile(heights, block_max, node_row[i], node_col[i], node_dist[i], step,
                                              alt, radius, h_max, np.inf, EXACT, rises)
        k = n_el - 1  # lowest row not yet filled
        last_value = sea_value
        for j in range(n_rises):
            ratio = rises[j, 0]
            if k >= 0 and ratio >= tan_rows[k]:
                d = rises[j, 1]
                transmit = math.exp(-haze_per_m * d)
                # the radiance of the cell the height came from: a sample on a row or column of
                # centres (most maxima) sits on the edge of two cells, and the next one may be
                # nodata (NaN, e.g. beyond a reprojected tile's edge)
                cr = int(rises[j, 5])
                cc = int(rises[j, 6])
                albedo = _bilinear_in_cell(radiance, cr, cc, rises[j, 3] - cr, rises[j, 4] - cc)
                value = albedo * transmit + haze_value * (1.0 - transmit)
                while k >= 0 and ratio >= tan_rows[k]:
                    col[q, k] = value
                    k -= 1
                last_value = value
        if n_rises > 0:
            best, best_h = rises[n_rises - 1, 0], rises[n_rises - 1, 2]
        else:
            best, best_h = -np.inf, np.nan
        sea = not (best > math.tan(-dip)) or not (best_h > 0.0)
        boundary = math.atan(best) if not sea else -dip
        if ended != HIDDEN_BEYOND and sea:
            # the curved sea beyond the DSM, up to its horizon
            while k >= 0 and el_rows[k] < -dip:
                last_value = sea_rows[k]
                col[q, k] = last_value
                k -= 1
        top_filled = k + 1
        for kk in range(top_filled):
            col[q, kk] = sky_rows[kk]
        # antialias: the boundary's coverage of the rows on either side of it
        if top_filled < n_el:
            lower = el_rows[top_filled] - 0.5 * el_step
            if boundary < lower + el_step:
                cov = (boundary - lower) / el_step
                col[q, top_filled] = cov * col[q, top_filled] + (1.0 - cov) * sky_rows[top_filled]
        if top_filled >= 1:
            lower = el_rows[top_filled - 1] - 0.5 * el_step
            if boundary > lower:
                cov = (boundary - lower) / el_step
                col[q, top_filled - 1] = cov * last_value + (1.0 - cov) * sky_rows[top_filled - 1]
        out_ratio[i] = best
        if n_rises > 0:
            out_dist[i] = rises[n_rises - 1, 1]
            out_height[i] = best_h
            out_row[i] = rises[n_rises - 1, 3]
            out_col[i] = rises[n_rises - 1, 4]
        else:
            out_dist[i] = np.nan
            out_height[i] = np.nan
            out_row[i] = np.nan
            out_col[i] = np.nan
        out_sea[i] = sea
        if q == group - 1 or i == n - 1:
            first = i - q
            for kk in range(n_el):
                for qq in range(q + 1):
                    pano[kk, first + qq] = col[qq, kk]


@njit(cache=True)
def _resample(pano, coarse_az, coarse_el, block, out):
    """out[y, x] = pano bilinear at the panorama coordinates of pixel (x, y).

    ``coarse_az``/``coarse_el`` (ny, nx) hold panorama coordinates at pixels
    u = (j - 0.5) block - 0.5 (same for v); they are interpolated bilinearly.
    """
    height, width = out.shape
    n_el, n_az = pano.shape
    nx = coarse_az.shape[1]
    inv = 1.0 / block
    row_az = np.empty(nx)
    row_el = np.empty(nx)
    for y in range(height):
        gy = (y + 0.5) * inv + 0.5
        j0 = int(gy)
        fy = gy - j0
        for i in range(nx):
            row_az[i] = coarse_az[j0, i] * (1.0 - fy) + coarse_az[j0 + 1, i] * fy
            row_el[i] = coarse_el[j0, i] * (1.0 - fy) + coarse_el[j0 + 1, i] * fy
        for x in range(width):
            gx = (x + 0.5) * inv + 0.5
            i0 = int(gx)
            fx = gx - i0
            a = row_az[i0] + (row_az[i0 + 1] - row_az[i0]) * fx
            e = row_el[i0] + (row_el[i0 + 1] - row_el[i0]) * fx
            a = min(max(a, 0.0), n_az - 1.000001)
            e = min(max(e, 0.0), n_el - 1.000001)
            ia = int(a)
            ie = int(e)
            fa = a - ia
            fe = e - ie
            left = pano[ie, ia] + (pano[ie + 1, ia] - pano[ie, ia]) * fe
            right = pano[ie, ia + 1] + (pano[ie + 1, ia + 1] - pano[ie, ia + 1]) * fe
            out[y, x] = left + (right - left) * fa


# ---------------------------------------------------------------------- renderer
def terrain_radiance_grid(dsm: Dsm, scene: SkylineScene) -> np.ndarray:
    """Per-cell terrain radiance before haze: shading x texture; the sea where h == 0."""
    h = dsm.heights_m
    cw, ch = dsm.cell_size_xy_m
    filled = np.where(np.isfinite(h), h, 0.0).astype(np.float32)
    dz_dx = cv2.Sobel(filled, cv2.CV_32F, 1, 0, ksize=3) / np.float32(8.0 * cw)
    dz_drow = cv2.Sobel(filled, cv2.CV_32F, 0, 1, ksize=3) / np.float32(8.0 * ch)
    dz_dy = -dz_drow if dsm.transform.e < 0 else dz_drow  # y north
    sun_az = math.radians(scene.sun_azimuth_deg)
    sun_el = math.radians(scene.sun_elevation_deg)
    sun = np.array([math.cos(sun_el) * math.sin(sun_az), math.cos(sun_el) * math.cos(sun_az),
                    math.sin(sun_el)], dtype=np.float32)  # east, north, up
    norm = np.sqrt(dz_dx * dz_dx + dz_dy * dz_dy + 1.0)
    lambert = np.clip((-dz_dx * sun[0] - dz_dy * sun[1] + sun[2]) / norm, 0.0, 1.0)
    flat = max(sun[2], 1e-3)
    light = (1.0 - scene.shading) + scene.shading * np.minimum(lambert / flat, 2.0) * 0.5
    rng = np.random.default_rng(scene.texture_seed)
    texture = rng.standard_normal(h.shape, dtype=np.float32)
    texture = cv2.GaussianBlur(texture, (3, 3), 0.7) * np.float32(scene.texture / 0.45)
    terrain = np.float32(scene.terrain_brightness) * light * (1.0 + texture)
    out = np.where(h > 0, terrain, np.float32(scene.sea_brightness)).astype(np.float32)
    out[~np.isfinite(h)] = np.nan
    return np.clip(out, 0.0, 1.0, out=out)


def _sea_radiance(el_rows: np.ndarray, alt: float, radius: float, scene: SkylineScene) -> np.ndarray:
    """Radiance of the curved sea along lines of sight at elevations ``el_rows`` (below the
    horizon), hazed over the slant distance; the haze colour at and above the horizon."""
    depression = -np.asarray(el_rows, dtype=np.float64)
    b = (radius + alt) * np.sin(depression)
    c = alt * (2.0 * radius + alt)
    disc = b * b - c
    hit = (depression > 0) & (disc >= 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        slant = np.where(hit, c / (b + np.sqrt(np.where(hit, disc, 0.0))), 0.0)
    transmit = np.where(hit, np.exp(-scene.haze_per_km / 1000.0 * slant), 0.0)
    return scene.sea_brightness * transmit + scene.sky_horizon_brightness * (1.0 - transmit)


class SkylineRenderer:
    """Renders photos of one DSM and scene; holds the per-DSM radiance grid between photos."""

    def __init__(self, dsm: Dsm, scene: SkylineScene = SkylineScene()):
        dsm = dsm.drawn()  # the terrain the DSM stands for (its spline surface unless bilinear)
        self.dsm = dsm
        self.scene = scene
        self.radiance = terrain_radiance_grid(dsm, scene)
        self.h_max = dsm.max_height_m()
        self._buffers: dict[str, np.ndarray] = {}

    def _buffer(self, name: str, shape: tuple[int, int]) -> np.ndarray:
        # Reused between photos: first touching a few hundred MB costs more than rendering.
        flat = self._buffers.get(name)
        size = shape[0] * shape[1]
        if flat is None or flat.size < size:
            flat = np.empty(size, dtype=np.float32)
            self._buffers[name] = flat
        return flat[:size].reshape(shape)

    def render(self, camera: Camera, sensor: SensorModel = SensorModel(),
               rng: np.random.Generator | None = None, keep_radiance: bool = False) -> RenderedPhoto:
        """Render the photo ``camera`` takes (its pose; ``sensor.distortion`` if given)."""
        import time

        start = time.perf_counter()
        rng = np.random.default_rng(0) if rng is None else rng
        if sensor.distortion is not None:
            camera = camera.with_spec(replace(camera.spec, distortion=sensor.distortion))
        scene = self.scene
        intr = camera.intrinsics
        width, height = intr.width, intr.height
        step = scene.panorama_step_px * intr.pixel_angle_rad()
        lat, lon, alt = camera.frame.lat_deg, camera.frame.lon_deg, camera.altitude_m
        if abs(camera.position_ned[0]) > 1e-6 or abs(camera.position_ned[1]) > 1e-6:
            lat_a, lon_a, _ = camera.frame.ned_to_geodetic(camera.position_ned)
            lat, lon = float(lat_a), float(lon_a)
        # every pixel's line of sight, on a coarse grid (the map is smooth), then interpolated
        block = 16 if min(width, height) >= 1500 else 4
        nx, ny = -(-width // block) + 2, -(-height // block) + 2
        u = (np.arange(nx) - 1 + 0.5) * block - 0.5
        v = (np.arange(ny) - 1 + 0.5) * block - 0.5
        uu, vv = np.meshgrid(u, v)
        rays = camera.pixel_rays_ned(np.column_stack([uu.ravel(), vv.ravel()]))
        if not np.isfinite(rays).all():
            raise BadInputError("distortion", "the lens model does not invert over the whole image")
        yaw = math.atan2(*camera.ned_from_camera.apply([0.0, 0.0, 1.0])[[1, 0]])
        az = np.mod(np.arctan2(rays[:, 1], rays[:, 0]) - yaw + math.pi, 2 * math.pi) - math.pi
        el = np.arctan2(-rays[:, 2], np.hypot(rays[:, 0], rays[:, 1]))
        if np.abs(el).max() > math.radians(85.0) or np.ptp(az) > math.radians(300.0):
            raise BadInputError("attitude", "the view reaches the zenith or nadir; the skyline renderer "
                                "needs the skyline in a view within 85 deg of the horizontal")
        margin = 3 * step
        az0 = az.min() - margin
        el_top = el.max() + margin
        n_az = int(math.ceil((az.max() + margin - az0) / step)) + 1
        n_el = int(math.ceil((el_top - (el.min() - margin)) / step)) + 1
        azimuth = np.mod(yaw + az0 + np.arange(n_az) * step, 2 * math.pi)
        el_rows = el_top - np.arange(n_el) * step
        r_eff = effective_radius_m(camera.radius_m, camera.refraction)
        sky_rows = (scene.sky_horizon_brightness + (scene.sky_zenith_brightness - scene.sky_horizon_brightness)
                    * (1.0 - np.exp(-np.maximum(el_rows, 0.0) / math.radians(scene.sky_scale_deg))))
        sea_rows = _sea_radiance(el_rows, alt, r_eff, scene)
        config = SkylineConfig(n_lines=n_az, refraction=camera.refraction)
        node_row, node_col, node_dist = profile_nodes(self.dsm, lat, lon, azimuth, config)
        pano = self._buffer("panorama", (n_el, n_az))
        ratio, dist, hgt, prow, pcol = (np.empty(n_az) for _ in range(5))
        sea = np.empty(n_az, dtype=np.bool_)
        ground = float(self.dsm.sample_bilinear(*self.dsm.position_xy(lat, lon)))
        if math.isfinite(ground) and alt <= ground:
            raise BadInputError("alt_m", f"the camera must be above the DSM surface ({ground:.1f} m), got {alt}")
        _render_panorama(self.dsm.heights_m, self.dsm.block_max_m(), self.radiance, np.ascontiguousarray(node_row),
                         np.ascontiguousarray(node_col), np.ascontiguousarray(node_dist),
                         config.step_cells, alt, r_eff, self.h_max, np.tan(el_rows), el_rows, step,
                         sky_rows.astype(np.float64), sea_rows, scene.haze_per_km / 1000.0,
                         scene.sky_horizon_brightness, scene.sea_brightness, pano, ratio, dist, hgt,
                         prow, pcol, sea)
        # panorama coordinates of each pixel: the panorama is stored (elevation, azimuth)
        map_az = ((az - az0) / step).reshape(ny, nx)
        map_el = ((el_top - el) / step).reshape(ny, nx)
        radiance = self._buffer("image", (height, width))
        _resample(pano, map_az.astype(np.float64), map_el.astype(np.float64), block, radiance)
        image = sensor.apply(radiance, rng)
        elements = elements_of_maxima(self.dsm, lat, lon, alt, azimuth, ratio, dist, hgt, prow, pcol,
                                      camera.radius_m, camera.refraction, sea)
        rows = skyline_rows(camera, elements)
        return RenderedPhoto(image, rows, camera, elements, time.perf_counter() - start,
                             radiance.copy() if keep_radiance else None)


def skyline_rows(camera: Camera, elements: SkylineElements) -> np.ndarray:
    """(W,) sub-pixel row of the projected skyline elements in each image column.

    Observed (distorted) pixels of ``camera``; NaN where the skyline is outside the image.
    """
    pixels = camera.project_directions(elements.directions_ned())
    good = np.isfinite(pixels).all(axis=1)
    pixels = pixels[good]
    width, height = camera.intrinsics.width, camera.intrinsics.height
    out = np.full(width, np.nan)
    if len(pixels) < 2:
        return out
    order = np.argsort(pixels[:, 0])
    u, v = pixels[order, 0], pixels[order, 1]
    columns = np.arange(width, dtype=np.float64)
    inside = (columns >= u[0]) & (columns <= u[-1])
    out[inside] = np.interp(columns[inside], u, v)
    out[(out < -0.5) | (out > height - 0.5)] = np.nan
    return out


def render_skyline_photo(dsm: Dsm, camera: Camera, scene: SkylineScene = SkylineScene(),
                         sensor: SensorModel = SensorModel(),
                         rng: np.random.Generator | None = None) -> RenderedPhoto:
    """Render one photo of ``dsm`` seen by ``camera`` (see :class:`SkylineRenderer` for many)."""
    return SkylineRenderer(dsm, scene).render(camera, sensor, rng)
