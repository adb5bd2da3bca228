"""Standard IAMSAR search patterns as waypoint lists (thesis fig. A.14 and beyond).

All waypoints are (north_m, east_m) in the local frame of the datum. Courses are in
radians clockwise from north; a right turn adds +pi/2.
"""

from __future__ import annotations

import math

import numpy as np

from seacam.errors import BadInputError
from seacam.validate import positive

__all__ = ["expanding_square", "sector_search", "parallel_track", "split_pattern", "PATTERNS", "MAX_WAYPOINTS"]

#: The most waypoints a pattern may have (QGroundControl and autopilots hold far fewer).
MAX_WAYPOINTS = 20_000


def _check_count(count: float, what: str) -> None:
    if not count <= MAX_WAYPOINTS:
        raise BadInputError("spacing_m", f"{what} would need {count:.3g} waypoints (at most "
                            f"{MAX_WAYPOINTS:,}): use a wider spacing or a smaller area")


def _unit(course_rad: float) -> np.ndarray:
    return np.array([math.cos(course_rad), math.sin(course_rad)])


def expanding_square(spacing_m: float, side_m: float, datum_ne=(0.0, 0.0),
                     first_course_rad: float = 0.0) -> np.ndarray:
    """Expanding square (IAMSAR SS) from the datum: legs S, S, 2S, 2S, 3S, ... turning
    right 90 deg, until a leg would exceed ``side_m``; track spacing = S.

    Returns (W, 2) waypoints, the datum first.
    """
    spacing = positive("spacing_m", spacing_m)
    side = positive("side_m", side_m)
    if spacing > side:
        raise BadInputError("spacing_m", f"must be <= the side of the area ({side:g} m), got {spacing:g}")
    _check_count(2.0 * side / spacing + 1.0, f"an expanding square of side {side:g} m and spacing {spacing:g} m")
    points = [np.asarray(datum_ne, float)]
    course = first_course_rad
    leg = 1
    while leg * spacing <= side + 1e-9:
        for _ in range(2):
            points.append(points[-1] + leg * spacing * _unit(course))
            course += math.pi / 2.0
        leg += 1
    return np.array(points)


def _rings(half_widths_m, first_course_rad: float) -> np.ndarray:
    """Closed square rings of the given half-widths around the datum, flown outwards: from
    the datum (or the last ring's rear-left corner) diagonally out to the ring's rear-left
    corner, then ahead, right, back and left round it (in the frame of the first course;
    closed, because a spiral's step would leave a gap as long as the ring spacing).
    Returns (W, 2) ne waypoints, the datum first."""
    ahead, right = _unit(first_course_rad), _unit(first_course_rad + math.pi / 2.0)
    points = [(0.0, 0.0)]
    for h in half_widths_m:
        points += [(-h, -h), (h, -h), (h, h), (-h, h), (-h, -h)]
    local = np.array(points)
    return local[:, :1] * ahead + local[:, 1:] * right


def sector_search(radius_m: float, datum_ne=(0.0, 0.0), first_course_rad: float = 0.0,
                  passes: int = 2) -> np.ndarray:
    """Sector search (IAMSAR VS): three 120-deg-turn triangles through the datum with
    legs of ``radius_m``; a second pass is rotated by 30 deg.

    Returns (W, 2) waypoints, starting and passing through the datum.
    """
    radius = positive("radius_m", radius_m)
    if not 1 <= int(passes) <= MAX_WAYPOINTS // 9:
        raise BadInputError("passes", f"must be in [1, {MAX_WAYPOINTS // 9}], got {passes}")
    datum = np.asarray(datum_ne, float)
    points = [datum]
    for p in range(int(passes)):
        base = first_course_rad + p * math.radians(30.0)
        for bearing_deg in (0, 60, None, 240, 300, None, 120, 180, None):
            if bearing_deg is None:
                points.append(datum)
            else:
                points.append(datum + radius * _unit(base + math.radians(bearing_deg)))
    return np.array(points)


def parallel_track(spacing_m: float, origin_ne, size_m, start_corner: str = "se",
                   along: str = "north") -> np.ndarray:
    """Parallel track (IAMSAR PS) over the rectangle with south-west corner ``origin_ne``
    and extent ``size_m`` (north, east): lanes ``spacing_m`` apart, the first S/2 inside
    the edge, starting at ``start_corner`` (ne, nw, se, sw); ``along`` = lane direction.

    Returns (W, 2) waypoints (two per lane).
    """
    spacing = positive("spacing_m", spacing_m)
    n0, e0 = float(origin_ne[0]), float(origin_ne[1])
    height, width = positive("size_north_m", size_m[0]), positive("size_east_m", size_m[1])
    if start_corner not in ("ne", "nw", "se", "sw"):
        raise BadInputError("start_corner", f"must be ne, nw, se or sw, got {start_corner!r}")
    if along not in ("north", "east"):
        raise BadInputError("along", f"must be 'north' or 'east', got {along!r}")
    across_len = width if along == "north" else height
    _check_count(2.0 * math.ceil(across_len / spacing), f"parallel tracks {spacing:g} m apart over {across_len:g} m")
    lanes = max(1, int(math.ceil(across_len / spacing - 1e-9)))
    offsets = (np.arange(lanes) + 0.5) * spacing
    offsets = np.minimum(offsets, across_len - 0.5 * min(spacing, across_len))
    from_north = start_corner[0] == "n"
    from_east = start_corner[1] == "e"
    points = []
    for k, off in enumerate(offsets):
        if along == "north":
            east = e0 + width - off if from_east else e0 + off
            ends = [n0 + height, n0] if from_north else [n0, n0 + height]
            if k % 2:
                ends = ends[::-1]
            points += [(ends[0], east), (ends[1], east)]
        else:
            north = n0 + height - off if from_north else n0 + off
            ends = [e0 + width, e0] if from_east else [e0, e0 + width]
            if k % 2:
                ends = ends[::-1]
            points += [(north, ends[0]), (north, ends[1])]
    return np.array(points, float)


def split_pattern(kind: str, aircraft: int, spacing_m: float, side_m: float,
                  first_course_rad: float = 0.0, radius_m: float | None = None) -> list[np.ndarray]:
    """One IAMSAR pattern over the square of side ``side_m`` centred on the datum, shared
    by ``aircraft`` aircraft; returns a (W_k, 2) waypoint array per aircraft.

    - ``parallel``: the square is cut into as many strips side by side (west to east),
      each searched by parallel tracks ``spacing_m`` apart;
    - ``expanding-square``: offset expanding squares from the datum, as closed square
      rings of half-width (j + 1/2) S (the last S/2 inside the edge, as the parallel
      tracks' first lane); aircraft k flies the rings with j = k (mod N), so each has
      spacing N S and together they leave no point farther than S/2 from a track
      (along the sides; (2 - sqrt 2) S on the diagonals); one aircraft flies the IAMSAR
      spiral of :func:`expanding_square`;
    - ``sector``: one pass each, the k-th turned by k x 60 / N degrees (two aircraft fly
      the two passes of :func:`sector_search`).
    """
    count = int(aircraft)
    if not 1 <= count <= 64:
        raise BadInputError("uavs", f"must be in [1, 64], got {aircraft}")
    spacing, side = positive("spacing_m", spacing_m), positive("side_m", side_m)
    if kind == "parallel":
        strip = side / count
        return [parallel_track(spacing, (-side / 2.0, -side / 2.0 + k * strip), (side, strip),
                               start_corner="sw") for k in range(count)]
    if kind == "expanding-square" and count == 1:
        return [expanding_square(spacing, side, first_course_rad=first_course_rad)]
    if kind == "expanding-square":
        if count * spacing > side / 2.0:
            raise BadInputError("spacing_m", f"{count} squares of spacing {count} x {spacing:g} m do not fit "
                                f"a side of {side:g} m")
        _check_count(2.0 * side / spacing + 1.0, f"expanding squares of side {side:g} m and spacing {spacing:g} m")
        return [_rings((np.arange(k, side / 2.0 / spacing - 0.5 + 1e-9, count) + 0.5) * spacing,
                       first_course_rad) for k in range(count)]
    if kind == "sector":
        radius = side / 2.0 if radius_m is None else radius_m
        return [sector_search(radius, first_course_rad=first_course_rad + math.radians(60.0 * k / count),
                              passes=1 if count > 1 else 2) for k in range(count)]
    raise BadInputError("pattern", f"must be one of {', '.join(PATTERNS)}, got {kind!r}")


PATTERNS = ("expanding-square", "sector", "parallel")
