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
from functools import lru_cache

import numpy as np
import shapely
from numba import njit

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
    # the raster, from object_views: (row0, col0, coverage) of the union and of each part
    # (sensor.pixel_coverage), and the union window's wave visibility (None: no waves)
    coverage: tuple | None = None
    part_coverage: list | None = None
    visible: np.ndarray | None = None


@njit(cache=True)
def _hull_indices(points):
    """Andrew's monotone chain: indices of the convex hull's vertices of (N, 2) points,
    clockwise in (x, y) from the lowest (lowest y, then x) as shapely's hulls (collinear
    and repeated points dropped)."""
    n = points.shape[0]
    order = np.argsort(points[:, 1], kind="mergesort")
    order = order[np.argsort(points[order, 0], kind="mergesort")]  # by x, ties by y
    hull = np.empty(2 * n + 1, np.int64)
    size = 0
    for sweep in range(2):  # the lower chain left to right, then the upper right to left
        start = size
        for j in range(n):
            i = order[j] if sweep == 0 else order[n - 1 - j]
            while size >= start + 2:
                a, b = hull[size - 2], hull[size - 1]
                cross = ((points[b, 0] - points[a, 0]) * (points[i, 1] - points[a, 1])
                         - (points[b, 1] - points[a, 1]) * (points[i, 0] - points[a, 0]))
                if cross > 0.0:
                    break
                size -= 1
            hull[size] = i
            size += 1
        size -= 1  # each chain's last point starts the other
    ring = hull[:size][::-1].copy()  # counter-clockwise -> clockwise
    first = 0  # from the lowest vertex (lowest y, then x: no two vertices are equal)
    for j in range(1, size):
        p, q = ring[j], ring[first]
        if points[p, 1] < points[q, 1] or (points[p, 1] == points[q, 1] and points[p, 0] < points[q, 0]):
            first = j
    return np.concatenate((ring[first:], ring[:first]))


def convex_hull_px(points: np.ndarray) -> np.ndarray:
    """The convex hull (M, 2) of points (N, 2), clockwise from its lowest vertex (lowest y,
    then x), the ring GEOS gives; fewer than 3 vertices when the points have no area."""
    points = np.ascontiguousarray(points, np.float64)
    if len(points) < 3:
        return points[:0]
    return points[_hull_indices(points)]


def _hull_polygon(points: np.ndarray):
    """The convex hull of points as a shapely polygon (empty when it has no area)."""
    hull = convex_hull_px(points)
    return shapely.Polygon(hull) if len(hull) >= 3 else shapely.Polygon()


def _prism_silhouette(camera: Camera, foot_ned, outline_ne, height_m, radius_m, densify=6, convex=False):
    """The exact silhouette of a vertical prism: union of its bottom, its top and its sides
    (for a convex footprint and no lens distortion: the hull of the corners' images)."""
    d = camera.distortion
    pinhole = d.k1 == 0 and d.k2 == 0 and d.k3 == 0 and d.p1 == 0 and d.p2 == 0
    if convex and pinhole:
        # a pinhole maps the edges to straight lines: the hull of the corners' images is the
        # hull of the whole prism's (no points along the edges needed)
        dense = np.asarray(outline_ne, np.float64)
    else:  # a lens bends the edges' images: points along them
        s = np.linspace(0.0, 1.0, densify, endpoint=False)
        closed = np.vstack([outline_ne, outline_ne[:1]])
        dense = (closed[:-1, None, :] + s[None, :, None] * (closed[1:] - closed[:-1])[:, None, :]).reshape(-1, 2)
    bottom = np.column_stack([foot_ned[0] + dense[:, 0], foot_ned[1] + dense[:, 1],
                              np.full(len(dense), foot_ned[2])])
    top = bottom - [0.0, 0.0, height_m]
    both = camera.project_ned(np.vstack([bottom, top]))
    pb, pt = both[:len(bottom)], both[len(bottom):]
    if not np.isfinite(both).all():
        return None
    if convex and pinhole:
        return _hull_polygon(both)
    pieces = [shapely.Polygon(pb).buffer(0)]
    if height_m > 0:
        pieces.append(shapely.Polygon(pt).buffer(0))
        nb, nt = np.roll(pb, -1, axis=0), np.roll(pt, -1, axis=0)
        quads = shapely.polygons(np.stack([pb, nb, nt, pt, pb], axis=1))
        pieces += list(shapely.make_valid(quads))
    return shapely.union_all(pieces)


@lru_cache(maxsize=4)
def _unit_sphere(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Points of the unit sphere on n // 2 + 1 latitudes by n longitudes (N, 3), and the
    unit circle at 4 n angles (4 n, 2) for a waterline (read-only: shared by every call)."""
    lat, lon = np.meshgrid(np.linspace(-math.pi / 2, math.pi / 2, n // 2 + 1),
                           np.linspace(0, 2 * math.pi, n, endpoint=False))
    sphere = np.column_stack([(np.cos(lat) * np.cos(lon)).ravel(), (np.cos(lat) * np.sin(lon)).ravel(),
                              np.sin(lat).ravel()])
    a = np.linspace(0, 2 * math.pi, 4 * n, endpoint=False)
    circle = np.column_stack([np.cos(a), np.sin(a)])
    sphere.flags.writeable = circle.flags.writeable = False
    return sphere, circle


def _sphere_silhouette(camera: Camera, centre_ned, radius_m, sea_down_m, n=48):
    """Silhouette of the part of a sphere above the sea (sea level at ``sea_down_m``)."""
    sphere, circle = _unit_sphere(n)
    points = centre_ned + radius_m * sphere
    depth = sea_down_m - centre_ned[2]  # centre's height above the sea
    if depth < radius_m:  # the waterline circle, and nothing below it
        r = math.sqrt(radius_m**2 - depth**2) if depth > -radius_m else 0.0
        ring = np.column_stack([centre_ned[0] + r * circle[:, 0], centre_ned[1] + r * circle[:, 1],
                                np.full(len(circle), sea_down_m)])
        points = np.vstack([points[points[:, 2] <= sea_down_m], ring])
    pixels = camera.project_ned(points)
    if not np.isfinite(pixels).all():
        return None
    return _hull_polygon(pixels)


@njit(cache=True)
def _is_convex(outline: np.ndarray) -> bool:
    """Whether a polygon (M, 2) turns the same way at every vertex."""
    m = outline.shape[0]
    left = right = True
    for i in range(m):
        a, b, c = outline[i], outline[(i + 1) % m], outline[(i + 2) % m]
        cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        left &= cross >= -1e-12
        right &= cross <= 1e-12
    return left or right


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
        lifts[riding] = waves.sample_height(feet[riding, 0], feet[riding, 1], 0.0)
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
        outline = polygons[0] if len(polygons) == 1 else shapely.union_all(polygons)
        k = camera.intrinsics
        if not outline.intersects(shapely.box(-0.5, -0.5, k.width - 0.5, k.height - 0.5)):
            continue
        # a floating object's outline on the sea: the hull of its parts' (that of their union)
        world_outline = convex_hull_px(np.vstack(world)) if obj.cls not in ("ice", "polygon") \
            else np.asarray(world[0])
        views.append(ObjectView(index, obj, foot, kept, polygons, outline, world_outline, lift))
    _rasterise(views, camera.intrinsics.width, camera.intrinsics.height, camera, waves)
    return views


def _rasterise(views: list[ObjectView], width: int, height: int, camera: Camera | None = None, waves=None) -> None:
    """Each view's exact coverage windows (its union's and its parts') and, with waves,
    the union window's wave visibility: every object's lines of sight in one sampling."""
    for view in views:
        view.coverage = pixel_coverage(view.outline, width, height)
        view.part_coverage = [view.coverage if len(view.part_polygons) == 1 else pixel_coverage(poly, width, height)
                              for poly in view.part_polygons]
    if waves is None:
        return
    hiding = [view for view in views if view.obj.cls not in ("ice", "polygon") and view.coverage[2].size]
    windows = [(view.coverage[0], view.coverage[1], view.coverage[2].shape) for view in hiding]
    for view, visible in zip(hiding, waves_visibility(camera, waves, hiding, windows)):
        view.visible = visible


def wave_visibility(camera: Camera, waves, view: ObjectView, row0: int, col0: int, shape) -> np.ndarray:
    """Which pixels of an object's window (``shape`` at row0, col0) the waves in front
    leave visible (H, W) 0/1: :func:`waves_visibility` of one object."""
    return waves_visibility(camera, waves, [view], [(row0, col0, shape)])[0]


_LOOK_BACK_M = np.array([0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0])


def waves_visibility(camera: Camera, waves, views: list[ObjectView], windows: list) -> list[np.ndarray]:
    """Which pixels of each object's window (row0, col0, shape) the waves in front leave
    visible, (H, W) float32 0/1 each.

    Along each pixel's line of sight, at 0.25-32 m before the object, a crest higher than
    the line hides it; only points outside the object's own outline count, so a camera
    looking down sees over the waves and one at a grazing angle loses low objects behind
    them. All objects' rays come from one ``pixel_rays_ned`` and their waves from one
    sampling (a sampling's cost is mostly per call, not per point).
    """
    if not views:
        return []
    pixels = [np.column_stack([g[1].ravel(), g[0].ravel()]).astype(np.float64)
              for g in (np.mgrid[r0:r0 + shape[0], c0:c0 + shape[1]] for r0, c0, shape in windows)]
    rays = np.split(camera.pixel_rays_ned(np.vstack(pixels)), np.cumsum([len(p) for p in pixels])[:-1])
    crest = waves.max_height_m() + 1e-3
    lines, near, footprints = [], [], []
    for view, ray in zip(views, rays):
        foot = view.foot_ned
        to_object = float(np.linalg.norm(foot - camera.position_ned))
        t = np.clip(to_object - _LOOK_BACK_M, 0.0, None)
        points = camera.position_ned[None, None, :] + t[None, :, None] * ray[:, None, :]
        mean_sea_down = foot[2] + view.lift_m  # the foot rides the wave, lift_m above the mean sea
        height_above_sea = mean_sea_down - points[..., 2]
        # only a point of the line lower than the highest crest anywhere can be hidden: the
        # waves are sampled there alone (looking down, the few points closest to the object)
        candidate = height_above_sea < crest
        lines.append((candidate, height_above_sea[candidate], points.shape[:2]))
        near.append(points[candidate])
        footprints.append(np.full(int(candidate.sum()), to_object / camera.intrinsics.fy))
    near_all = np.vstack(near)
    eta_all = waves.sample_height(near_all[:, 0], near_all[:, 1], np.concatenate(footprints)) if len(near_all) \
        else np.zeros(0, np.float32)
    out = []
    for view, (r0, c0, shape), (candidate, height, line_shape), points, eta in zip(
            views, windows, lines, near, np.split(eta_all, np.cumsum([len(p) for p in near])[:-1])):
        hidden = np.zeros(line_shape, bool)
        if len(points):
            outline = shapely.Polygon(view.world_outline_ne) if len(view.world_outline_ne) >= 3 else None
            outside = ~shapely.contains_xy(outline, points[:, 0], points[:, 1]) if outline is not None \
                else np.ones(len(points), bool)
            hidden[candidate] = outside & (eta > height)
        out.append((~hidden.any(axis=1)).reshape(shape).astype(np.float32))
    return out


def composite(image: np.ndarray, view: ObjectView, colours: list, width: int, height: int,
              labels: np.ndarray | None = None, label: int = LABELS["object"], waves=None, camera=None):
    """Draw an object's parts into ``image`` (H, W[, C]) with their exact coverage.

    The object covers each pixel by its union silhouette's area; inside, parts are mixed
    painter-wise in the order given (lower first). ``colours`` one value (C,) or scalar
    per part. Returns the union's (row0, col0, coverage) window.
    """
    hides = waves is not None and view.obj.cls not in ("ice", "polygon")
    if view.coverage is None or (hides and view.visible is None):  # not rasterised with these waves yet
        _rasterise([view], width, height, camera, waves if hides else None)
    r0, c0, union = view.coverage
    if union.size == 0:
        return r0, c0, union
    rows, cols = slice(r0, r0 + union.shape[0]), slice(c0, c0 + union.shape[1])
    visible = view.visible if hides else None
    if visible is not None:
        union = union * visible
    channels = image.shape[2:] if image.ndim == 3 else ()
    layer = np.zeros(union.shape + channels, np.float32)
    acc = np.zeros(union.shape, np.float32)
    for (pr, pc, cov), colour in zip(view.part_coverage, colours):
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
