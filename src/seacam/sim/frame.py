"""What both sea renderers share for one frame: the rays, the horizon, the objects'
silhouettes and coverage, the label mask, and the image motion during the exposure.

All geometry goes through :class:`seacam.geometry.Camera` (its public methods): rays
from ``pixel_rays_ned`` on a coarse grid (smooth, interpolated by the kernels), the
horizon from ``horizon_pixels``, silhouettes from ``project_ned``, so the rendered image
and its truth agree with what geometry says the camera sees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from seacam.geometry import Camera
from seacam.sim.objects import object_parts
from seacam.sim.scene import SceneObject, SeaScene, sea_point_ned
from seacam.sim.sensor import pixel_coverage

__all__ = ["LABELS", "FrameGeometry", "frame_geometry", "ObjectView", "object_views", "motion_path_px",
           "composite", "RAY_STEP_PX"]

LABELS = {"sky": 0, "land": 1, "sea": 2, "ice": 3, "object": 4}
RAY_STEP_PX = 8


@dataclass
class FrameGeometry:
    """Rays on a coarse grid (every ``step`` px, (Hc, Wc, 3) NED), the horizon row of each
    column (W,) (NaN: not in that column), and whether a column without a horizon is all
    sea (``below``) or all sky."""

    camera: Camera
    rays_coarse: np.ndarray
    step: int
    horizon_v: np.ndarray
    all_sea: bool
    altitude_m: float


def frame_geometry(camera: Camera, step: int = RAY_STEP_PX) -> FrameGeometry:
    k = camera.intrinsics
    us = np.arange(0, k.width + step, step, dtype=np.float64)
    vs = np.arange(0, k.height + step, step, dtype=np.float64)
    uu, vv = np.meshgrid(us, vs)
    rays = camera.pixel_rays_ned(np.column_stack([uu.ravel(), vv.ravel()])).reshape(len(vs), len(us), 3)
    horizon = camera.horizon_pixels(n_points=7200, margin_px=2.0 * step)
    columns = np.arange(k.width, dtype=np.float64)
    horizon_v = np.full(k.width, np.nan)
    if len(horizon) >= 2:
        # the horizon seen from above: its sky side is where the rays point above it
        inside = (columns >= horizon[0, 0]) & (columns <= horizon[-1, 0])
        horizon_v[inside] = np.interp(columns[inside], horizon[:, 0], horizon[:, 1])
    centre = camera.back_project_sea(np.array([[k.cx, k.cy]]))
    all_sea = bool(np.isfinite(centre[0, 0])) and not np.isfinite(horizon_v).any()
    if not np.isfinite(horizon_v).any() and not all_sea:
        corners = camera.back_project_sea(np.array([[0, 0], [k.width - 1, 0], [0, k.height - 1],
                                                    [k.width - 1, k.height - 1]], float))
        all_sea = bool(np.isfinite(corners[:, 0]).all())
    return FrameGeometry(camera, rays.astype(np.float64), step, horizon_v, all_sea, camera.altitude_m)


def sea_labels(geometry: FrameGeometry) -> np.ndarray:
    """The label mask of the sky and the sea (H, W) uint8 (LABELS): a pixel is sea where
    at least half of it lies below the horizon, the line taken straight across the pixel
    at its column's row (v + 0.5 - h >= 0.5 for an upright camera: v >= h), with the sky
    above (rays above the horizon); a column without a horizon is all sea or all sky."""
    k = geometry.camera.intrinsics
    v = np.arange(k.height, dtype=np.float64)[:, None]
    h = geometry.horizon_v[None, :]
    with np.errstate(invalid="ignore"):
        sea = (v >= h) if _sky_is_up(geometry) else (v <= h)
    sea[:, np.isnan(geometry.horizon_v)] = geometry.all_sea
    labels = sea.view(np.uint8)
    labels *= np.uint8(LABELS["sea"] - LABELS["sky"])
    labels += np.uint8(LABELS["sky"])
    return labels


def _sky_is_up(geometry: FrameGeometry) -> bool:
    """True when the sky lies at smaller rows than the horizon (the camera is not upside down)."""
    r = geometry.rays_coarse
    return bool(r[0, r.shape[1] // 2, 2] <= r[-1, r.shape[1] // 2, 2])


@dataclass
class ObjectView:
    """One object in one frame: parts' silhouettes (shapely, pixels) and their union."""

    index: int
    obj: SceneObject
    foot_ned: np.ndarray
    parts: list
    part_polygons: list
    outline: object  # shapely geometry, pixels
    world_outline_ne: np.ndarray
    lift_m: float = 0.0  # the wave height the object rides on


def _prism_silhouette(camera: Camera, foot_ned, outline_ne, height_m, radius_m, densify=6, convex=False):
    """The exact silhouette of a vertical prism: union of its bottom, its top and its sides
    (for a convex footprint and no lens distortion: the hull of the corners' images)."""
    closed = np.vstack([outline_ne, outline_ne[:1]])
    s = np.linspace(0.0, 1.0, densify, endpoint=False)
    dense = np.vstack([a + s[:, None] * (b - a) for a, b in zip(closed[:-1], closed[1:])])
    bottom = np.column_stack([foot_ned[0] + dense[:, 0], foot_ned[1] + dense[:, 1],
                              np.full(len(dense), foot_ned[2])])
    top = bottom - [0.0, 0.0, height_m]
    both = camera.project_ned(np.vstack([bottom, top]))
    pb, pt = both[:len(bottom)], both[len(bottom):]
    if not np.isfinite(both).all():
        return None
    if convex and camera.distortion.k1 == 0 and camera.distortion.k2 == 0 and camera.distortion.k3 == 0:
        # a convex prism seen by a pinhole: its silhouette is the hull of its corners' images
        return shapely.convex_hull(shapely.multipoints(both))
    pieces = [shapely.Polygon(pb).buffer(0)]
    if height_m > 0:
        pieces.append(shapely.Polygon(pt).buffer(0))
        nb, nt = np.roll(pb, -1, axis=0), np.roll(pt, -1, axis=0)
        quads = shapely.polygons(np.stack([pb, nb, nt, pt, pb], axis=1))
        pieces += list(shapely.make_valid(quads))
    return shapely.union_all(pieces)


def _sphere_silhouette(camera: Camera, centre_ned, radius_m, sea_down_m, n=48):
    """Silhouette of the part of a sphere above the sea (sea level at ``sea_down_m``)."""
    lat, lon = np.meshgrid(np.linspace(-math.pi / 2, math.pi / 2, n // 2 + 1),
                           np.linspace(0, 2 * math.pi, n, endpoint=False))
    local = radius_m * np.column_stack([(np.cos(lat) * np.cos(lon)).ravel(), (np.cos(lat) * np.sin(lon)).ravel(),
                                        np.sin(lat).ravel()])
    points = centre_ned + local
    depth = sea_down_m - centre_ned[2]  # centre's height above the sea
    if depth < radius_m:  # the waterline circle, and nothing below it
        a = np.linspace(0, 2 * math.pi, 4 * n, endpoint=False)
        r = math.sqrt(radius_m**2 - depth**2) if depth > -radius_m else 0.0
        ring = np.column_stack([centre_ned[0] + r * np.cos(a), centre_ned[1] + r * np.sin(a),
                                np.full(len(a), sea_down_m)])
        points = np.vstack([points[points[:, 2] <= sea_down_m], ring])
    pixels = camera.project_ned(points)
    if not np.isfinite(pixels).all():
        return None
    return shapely.convex_hull(shapely.multipoints(pixels))


def _is_convex(outline: np.ndarray) -> bool:
    """Whether a polygon (M, 2) turns the same way at every vertex."""
    edges = np.roll(outline, -1, axis=0) - outline
    cross = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    return bool(np.all(cross >= -1e-12) or np.all(cross <= 1e-12))


def object_views(scene: SeaScene, camera: Camera, time_s: float, waves=None) -> list[ObjectView]:
    """Every object in front of the camera, with its parts' silhouettes in pixels.

    With ``waves`` (evaluated at ``time_s``) each object rides the wave height at its foot
    (ice and user polygons, large and rigid, stay at the mean level).
    """
    views = []
    feet = np.array([obj.foot_ne(time_s) for obj in scene.objects], np.float64).reshape(-1, 2)
    lifts = np.zeros(len(feet))
    riding = np.array([obj.cls not in ("ice", "polygon") for obj in scene.objects], bool)
    if waves is not None and riding.any():  # every object's wave height in one sampling
        lifts[riding] = waves.sample(feet[riding, 0], feet[riding, 1], 0.0)[0]
    for index, obj in enumerate(scene.objects):
        north, east = feet[index]
        lift = float(lifts[index])
        foot = sea_point_ned(north, east, lift, scene.radius_m)
        parts = object_parts(obj, time_s)
        polygons, kept = [], []
        world = []
        for part in parts:
            if part.kind == "sphere":
                centre = foot + [part.outline_m[0, 0], part.outline_m[0, 1], -part.height_m]
                poly = _sphere_silhouette(camera, centre, part.radius_m, foot[2])
                a = np.linspace(0, 2 * math.pi, 24, endpoint=False)
                r_water = math.sqrt(max(part.radius_m**2 - part.height_m**2, 0.0)) if part.height_m < part.radius_m \
                    else part.radius_m
                world.append(np.column_stack([north + part.outline_m[0, 0] + r_water * np.cos(a),
                                              east + part.outline_m[0, 1] + r_water * np.sin(a)]))
            else:
                offsets = part.outline_m if obj.cls not in ("ice", "polygon") else part.outline_m - [0, 0]
                if obj.cls in ("ice", "polygon"):
                    dn, de = north - obj.north_m, east - obj.east_m  # drift only
                    outline_ne = offsets + [dn, de]
                    poly = _prism_silhouette(camera, np.array([0.0, 0.0, foot[2]]), outline_ne, part.height_m, 0)
                    world.append(outline_ne)
                else:
                    poly = _prism_silhouette(camera, foot, offsets, part.height_m, 0, convex=_is_convex(offsets))
                    world.append(offsets + [north, east])
            if poly is None or poly.is_empty:
                polygons = None
                break
            polygons.append(poly)
            kept.append(part)
        if not polygons:
            continue
        outline = shapely.union_all(polygons)
        k = camera.intrinsics
        if not outline.intersects(shapely.box(-0.5, -0.5, k.width - 0.5, k.height - 0.5)):
            continue
        world_union = shapely.union_all([shapely.Polygon(w).buffer(0) for w in world])
        world_outline = np.asarray(shapely.convex_hull(world_union).exterior.coords)[:-1] if obj.cls not in (
            "ice", "polygon") else np.asarray(world[0])
        views.append(ObjectView(index, obj, foot, kept, polygons, outline, world_outline, lift))
    return views


def wave_visibility(camera: Camera, waves, view: ObjectView, row0: int, col0: int, shape) -> np.ndarray:
    """Which pixels of an object's window the waves in front leave visible (H, W) 0/1.

    Along each pixel's line of sight, at 0.25-32 m before the object, a crest higher than
    the line hides it; only points outside the object's own outline count, so a camera
    looking down sees over the waves and one at a grazing angle loses low objects behind
    them.
    """
    rows, cols = np.mgrid[row0:row0 + shape[0], col0:col0 + shape[1]]
    pixels = np.column_stack([cols.ravel(), rows.ravel()]).astype(np.float64)
    rays = camera.pixel_rays_ned(pixels)
    foot = view.foot_ned
    to_object = float(np.linalg.norm(foot - camera.position_ned))
    back = np.array([0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0])
    t = np.clip(to_object - back, 0.0, None)
    points = camera.position_ned[None, None, :] + t[None, :, None] * rays[:, None, :]
    mean_sea_down = foot[2] + view.lift_m  # the foot rides the wave, lift_m above the mean sea
    height_above_sea = mean_sea_down - points[..., 2]
    # only a point of the line lower than the highest crest anywhere can be hidden: the
    # waves are sampled there alone (looking down, the few points closest to the object)
    candidate = height_above_sea < waves.max_height_m() + 1e-3
    hidden = np.zeros(points.shape[:2], bool)
    if candidate.any():
        near = points[candidate]
        footprint = to_object / camera.intrinsics.fy
        eta = waves.sample(near[:, 0], near[:, 1], footprint)[0]
        outline = shapely.Polygon(view.world_outline_ne) if len(view.world_outline_ne) >= 3 else None
        outside = ~shapely.contains_xy(outline, near[:, 0], near[:, 1]) if outline is not None \
            else np.ones(len(near), bool)
        hidden[candidate] = outside & (eta > height_above_sea[candidate])
    return (~hidden.any(axis=1)).reshape(shape).astype(np.float32)


def composite(image: np.ndarray, view: ObjectView, colours: list, width: int, height: int,
              labels: np.ndarray | None = None, label: int = LABELS["object"], waves=None, camera=None):
    """Draw an object's parts into ``image`` (H, W[, C]) with their exact coverage.

    The object covers each pixel by its union silhouette's area; inside, parts are mixed
    painter-wise in the order given (lower first). ``colours`` one value (C,) or scalar
    per part. Returns the union's (row0, col0, coverage) window.
    """
    r0, c0, union = pixel_coverage(view.outline, width, height)
    if union.size == 0:
        return r0, c0, union
    rows, cols = slice(r0, r0 + union.shape[0]), slice(c0, c0 + union.shape[1])
    visible = None
    if waves is not None and view.obj.cls not in ("ice", "polygon"):
        visible = wave_visibility(camera, waves, view, r0, c0, union.shape)
        union = union * visible
    channels = image.shape[2:] if image.ndim == 3 else ()
    layer = np.zeros(union.shape + channels, np.float32)
    acc = np.zeros(union.shape, np.float32)
    for poly, colour in zip(view.part_polygons, colours):
        pr, pc, cov = pixel_coverage(poly, width, height)
        if cov.size == 0:
            continue
        sub = (slice(pr - r0, pr - r0 + cov.shape[0]), slice(pc - c0, pc - c0 + cov.shape[1]))
        if visible is not None:
            cov = cov * visible[sub]
        c = cov[(...,) + ((None,) * len(channels))] if channels else cov
        layer[sub] = layer[sub] * (1.0 - c) + np.asarray(colour, np.float32) * c
        acc[sub] = acc[sub] * (1.0 - cov) + cov
    with np.errstate(invalid="ignore", divide="ignore"):
        mix = np.where((acc > 0)[(...,) + ((None,) * len(channels))], layer / np.maximum(acc, 1e-12)[
            (...,) + ((None,) * len(channels))], 0.0)
    u = union[(...,) + ((None,) * len(channels))] if channels else union
    image[rows, cols] = image[rows, cols] * (1.0 - u) + mix * u
    if labels is not None:
        window = labels[rows, cols]
        window[union >= 0.5] = label
    return r0, c0, union


def motion_path_px(scene: SeaScene, time_s: float, exposure_s: float, samples: int | None = None,
                   index: int | None = None, mid: Camera | None = None) -> np.ndarray | None:
    """Image displacement (K, 2) of the scene point at the image centre during the
    exposure, relative to mid-exposure (from the camera poses at K instants; ``mid``: the
    camera at ``time_s`` when the caller has it, not posed again)."""
    from seacam.sim.scene import Track

    if exposure_s <= 0 or not isinstance(scene.path, Track):
        return None  # a pose table gives one pose per frame, no motion within it
    if samples is None:
        # a vibration needs its period resolved (8 samples a period); smooth motion 5 in all
        periods = max((v.frequency_hz * exposure_s for v in scene.path.vibration), default=0.0)
        samples = int(min(65, max(5, 8 * np.ceil(periods) + 1)))
    if mid is None:
        mid = scene.camera_at(time_s)
    k = mid.intrinsics
    centre = np.array([[k.cx, k.cy]])
    point = mid.back_project_sea(centre)[0]
    if not np.isfinite(point).all():  # looking at the sky: a far point along the ray
        point = mid.position_ned + 1e5 * mid.pixel_rays_ned(centre)[0]
    times = time_s + exposure_s * (np.linspace(0.0, 1.0, samples) - 0.5)
    path = np.array([(mid if t == time_s else scene.camera_at(t)).project_ned(point[None])[0] for t in times])
    if not np.isfinite(path).all():
        return None
    return path - path[samples // 2] if samples % 2 else path - path.mean(axis=0)
