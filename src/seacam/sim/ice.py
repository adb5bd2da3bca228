"""Sea ice beyond single floes: brash fields and melt ponds.

Brash (WMO: wreckage of other ice, pieces under 2 m across): :func:`brash_pieces` fills a
field polygon with small convex pieces up to a coverage fraction, sizes from a truncated
power law n(d) ~ d^-alpha between the smallest and largest piece (floe-size
distributions follow power laws; alpha ~ 2 for small floes), placed at random without
overlap (random sequential addition, largest first, so the gaps of open water between
them are what the coverage leaves; pieces do not raft). Each piece is its own scene object (class
``brash``): it rides the waves and is hidden by them like the other small objects, it
is labelled ice in the label mask and has its own truth (outline, mask, box,
smallest dimension). Random sequential addition of discs jams near 0.55 of the area,
and a piece fills ~0.7 of its disc: coverage is limited to 0.35 (denser brash, whose
pieces touch and raft, is not modelled), and a field whose pieces jam before the
coverage asked for is refused by the scene reader.

Melt ponds (:func:`melt_ponds`): darker, bluish pools of melt water on a floe's dry
top covering a fraction of it, a few ellipses clipped to the top, seeded by the floe's
outline so a floe keeps its ponds from frame to frame.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from seacam.sim.scene import SceneObject

__all__ = ["brash_pieces", "melt_ponds", "MAX_COVERAGE", "MAX_PIECES"]

MAX_COVERAGE = 0.35
MAX_PIECES = 20000


def _piece_sizes(rng: np.random.Generator, count: int, d_min: float, d_max: float, alpha: float) -> np.ndarray:
    """``count`` diameters from n(d) ~ d^-alpha on [d_min, d_max] (inverse CDF)."""
    u = rng.uniform(0.0, 1.0, count)
    if d_max <= d_min:
        return np.full(count, d_min)
    if abs(alpha - 1.0) < 1e-9:
        return d_min * (d_max / d_min) ** u
    a, b = d_min ** (1.0 - alpha), d_max ** (1.0 - alpha)
    return (a + u * (b - a)) ** (1.0 / (1.0 - alpha))


def _piece_outline(rng: np.random.Generator, diameter: float) -> np.ndarray:
    """A convex piece (M, 2) inside the disc of ``diameter`` round the origin: the hull of
    7 points at jittered, roughly even angles and 0.75-1 of the radius (blocky, not
    splinters)."""
    r = diameter / 2.0
    angles = 2.0 * math.pi * (np.arange(7) + rng.uniform(-0.3, 0.3, 7)) / 7.0 + rng.uniform(0.0, 2.0 * math.pi)
    radii = r * rng.uniform(0.75, 1.0, 7)
    hull = shapely.convex_hull(shapely.multipoints(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])))
    return np.asarray(hull.exterior.coords)[:-1]


def brash_pieces(outline_ne: np.ndarray, coverage: float, size_m: tuple[float, float], alpha: float,
                 height_m: float, seed, drift_mps: float = 0.0, drift_to_deg: float = 0.0,
                 name: str = "brash") -> list[SceneObject]:
    """The pieces of a brash field (module docstring): ``outline_ne`` (M, 2) the field's
    polygon (north, east m), ``coverage`` the fraction of it to cover, ``size_m``
    (smallest, largest) piece diameter, ``alpha`` the power law's exponent, ``height_m``
    the pieces' freeboard; every piece drifts with the field.

    A sample of pieces from the size distribution whose areas add up to the target is
    placed largest first (stopping at the target in a longer sample would keep only its
    largest pieces); where some found no room, more pieces of the same distribution are
    drawn and placed until the target is reached or 300 in a row found no room.
    """
    field = shapely.Polygon(outline_ne)
    edge = field.exterior
    shapely.prepare(field)
    shapely.prepare(edge)
    rng = np.random.default_rng(seed)
    target = min(coverage, MAX_COVERAGE) * field.area
    d_min, d_max = size_m

    def draw():
        d = float(_piece_sizes(rng, 1, d_min, d_max, alpha)[0])
        return d, _piece_outline(rng, d)

    sample, total = [], 0.0
    while total < target and len(sample) < MAX_PIECES:
        sample.append(draw())
        total += shapely.Polygon(sample[-1][1]).area
    sample.sort(key=lambda piece: -piece[0])
    n0, e0, n1, e1 = field.bounds
    cell = d_max  # a grid of cells one largest piece across: neighbours are within 2 cells
    grid: dict[tuple[int, int], list[tuple[float, float, float]]] = {}
    pieces, covered = [], 0.0

    def place(d: float, outline: np.ndarray) -> bool:
        r = d / 2.0
        candidates = rng.uniform([n0 + r, e0 + r], [n1 - r, e1 - r], (40, 2))
        inside = shapely.contains_xy(field, candidates[:, 0], candidates[:, 1])
        inside[inside] &= shapely.distance(edge, shapely.points(candidates[inside])) >= r
        for n, e in candidates[inside]:
            gi, gj = int((n - n0) // cell), int((e - e0) // cell)
            if any(math.hypot(n - pn, e - pe) < r + pr for i in range(gi - 2, gi + 3) for j in range(gj - 2, gj + 3)
                   for pn, pe, pr in grid.get((i, j), ())):
                continue
            grid.setdefault((gi, gj), []).append((n, e, r))
            pieces.append(SceneObject("brash", float(n), float(e), drift_mps=drift_mps, drift_to_deg=drift_to_deg,
                                      outline_m=outline, size_m=(0.0, 0.0, height_m),
                                      name=f"{name} piece {len(pieces) + 1}"))
            return True
        return False

    for d, outline in sample:
        if place(d, outline):
            covered += shapely.Polygon(outline).area
    misses = 0
    while covered < target and misses < 300 and len(pieces) < MAX_PIECES:
        d, outline = draw()
        if place(d, outline):
            covered, misses = covered + shapely.Polygon(outline).area, 0
        else:
            misses += 1
    return pieces


def melt_ponds(top_ne: np.ndarray, fraction: float) -> list[np.ndarray]:
    """Outlines (each (M, 2), north/east as ``top_ne``) of melt ponds covering about
    ``fraction`` of a floe's dry top ``top_ne`` (M, 2): ellipses clipped to the top,
    drawn from a generator seeded by the outline itself."""
    top = shapely.Polygon(top_ne)
    if fraction <= 0 or top.is_empty or top.area <= 0:
        return []
    rng = np.random.default_rng(np.frombuffer(np.round(np.asarray(top_ne, float), 3).tobytes(), np.uint32))
    target = fraction * top.area
    count = int(rng.integers(3, 8))
    a = np.linspace(0.0, 2.0 * math.pi, 20, endpoint=False)
    ponds, area = [], 0.0
    n0, e0, n1, e1 = top.bounds
    for _ in range(20 * count):
        if area >= target:
            break
        r = math.sqrt(target / count / math.pi) * rng.uniform(0.6, 1.4)
        centre = rng.uniform([n0, e0], [n1, e1])
        turn, ratio = rng.uniform(0.0, math.pi), rng.uniform(0.4, 1.0)
        ellipse = np.column_stack([r * np.cos(a), ratio * r * np.sin(a)])
        rot = np.array([[math.cos(turn), math.sin(turn)], [-math.sin(turn), math.cos(turn)]])
        pond = shapely.Polygon(centre + ellipse @ rot).intersection(top)
        pond = max(getattr(pond, "geoms", [pond]), key=lambda g: g.area) if not pond.is_empty else pond
        if not isinstance(pond, shapely.Polygon) or pond.area < 0.02 * target:
            continue
        ponds.append(pond)
        area = shapely.union_all(ponds).area  # ponds may overlap: one pool
    return [np.asarray(p.exterior.coords)[:-1] for p in ponds]
