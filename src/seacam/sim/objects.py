"""The scene objects' parts (thesis 5.3, 6.1): each object class at its real size as prisms
and spheres with their colour and warmth over the sea, a person in one of three poses."""

from __future__ import annotations

import math

import numpy as np

from seacam.sim.ice import melt_ponds
from seacam.sim.scene import COLOURS, Part, SceneObject

__all__ = ["object_parts", "MELT_POND_RGB"]

MELT_POND_RGB = (0.22, 0.42, 0.55)  # linear; melt ponds' albedo ~0.2-0.4 against bare ice's ~0.6-0.8


def _rect(length, width, centre=(0.0, 0.0)):
    l, w = length / 2.0, width / 2.0
    return np.array([[l, -w], [l, w], [-l, w], [-l, -w]]) + np.asarray(centre)


def _ellipse(length, width, centre=(0.0, 0.0), n=24):
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    return np.column_stack([length / 2 * np.cos(a), width / 2 * np.sin(a)]) + np.asarray(centre)


def _class_parts(obj: SceneObject, time_s: float) -> list[Part]:
    """The parts in the object's own axes (x forward along the heading, y to starboard)."""
    size = obj.size_m
    if obj.cls == "boat":
        # 26 ft (7.92 m), 2.5 m beam (thesis 5.2.6): hull with a pointed bow, cabin, outboard
        length, beam, height = size or (7.92, 2.5, 1.2)
        hull = np.array([[length / 2, 0], [length / 4, beam / 2], [-length / 2, beam / 2 * 0.9],
                         [-length / 2, -beam / 2 * 0.9], [length / 4, -beam / 2]])
        return [Part("hull", "prism", hull, 0.6 * height, COLOURS["white"], 2.0),
                Part("cabin", "prism", _rect(0.25 * length, 0.6 * beam, (0.05 * length, 0)), height,
                     COLOURS["grey"], 4.0),
                Part("engine", "prism", _rect(0.08 * length, 0.25 * beam, (-length / 2 - 0.04 * length, 0)),
                     0.75 * height, COLOURS["black"], 25.0)]
    if obj.cls == "pallet":
        length, width, height = size or (1.2, 0.8, 0.14)  # EUR pallet, 144 mm high, floats
        return [Part("deck", "prism", _rect(length, width), height * 0.4, COLOURS["wood"], 3.0)]
    if obj.cls == "buoy":
        diameter = (size or (0.6,))[0]
        colour = obj.colour if isinstance(obj.colour, tuple) else COLOURS.get(obj.colour or "red")
        # 1.5 K: a float in the shade or at night, barely above the sea (its 0.95 emissivity
        # reflects more cold sky than water does); a sunlit one is warmer: the scene's delta_t_k
        warm = obj.delta_t_k if obj.delta_t_k is not None else 1.5
        return [Part("buoy", "sphere", np.zeros((1, 2)), diameter * 0.25, colour, warm, diameter / 2.0)]
    if obj.cls == "person":
        suit = COLOURS["orange"]
        pose = obj.pose(time_s)
        if pose == "floating":  # on the back, long (thesis 6.1)
            return [Part("body", "prism", _ellipse(1.6, 0.5, (-0.15, 0)), 0.18, suit, 5.0),
                    Part("head", "sphere", np.array([[0.8, 0.0]]), 0.08, (0.6, 0.45, 0.35), 15.0, 0.11)]
        if pose == "swimming":
            return [Part("body", "prism", _ellipse(1.0, 0.55, (-0.2, 0)), 0.1, suit, 4.0),
                    Part("head", "sphere", np.array([[0.4, 0.0]]), 0.1, (0.6, 0.45, 0.35), 15.0, 0.11)]
        # upright: only head and shoulders out, down to 20 cm across (thesis 5.2.6, 6.1)
        return [Part("shoulders", "prism", _ellipse(0.3, 0.5), 0.12, suit, 5.0),
                Part("head", "sphere", np.zeros((1, 2)), 0.2, (0.6, 0.45, 0.35), 15.0, 0.11)]
    if obj.cls == "brash":  # a small piece, wet all over (awash), outline offsets from its foot
        colour = obj.colour if isinstance(obj.colour, tuple) else COLOURS.get(obj.colour or "ice")
        delta = obj.delta_t_k if obj.delta_t_k is not None else -2.0
        height = (size or (0, 0, 0.1))[2]
        return [Part("brash", "prism", np.asarray(obj.outline_m, float), height, tuple(0.8 * c for c in colour),
                     delta)]
    colour = obj.colour if isinstance(obj.colour, tuple) else COLOURS.get(obj.colour or ("ice" if obj.cls == "ice"
                                                                                          else "grey"))
    height = (size or (0, 0, 0.3 if obj.cls == "ice" else 0.5))[2]
    delta = obj.delta_t_k if obj.delta_t_k is not None else (-3.0 if obj.cls == "ice" else 3.0)
    outline = np.asarray(obj.outline_m, float)
    if obj.cls != "ice":
        return [Part(obj.cls, "prism", outline, height, colour, delta)]
    # a floe: its wet, darker rim (awash, melting) around the dry top, 0.6 m in from the edge,
    # melt ponds on the top (darker, bluish: melt water over ice, near 0 C)
    import shapely

    dry = shapely.Polygon(outline).buffer(-0.6, join_style="mitre")
    parts = [Part("wet edge", "prism", outline, height, tuple(0.55 * c for c in colour), delta + 1.5)]
    if isinstance(dry, shapely.Polygon) and not dry.is_empty:
        top = np.asarray(dry.exterior.coords)[:-1]
        parts.append(Part("ice", "prism", top, height * 1.01, colour, delta))
        for pond in melt_ponds(top, obj.melt_pond_fraction):
            parts.append(Part("melt pond", "prism", pond, height * 1.02, MELT_POND_RGB, delta + 2.0))
    return parts


def object_parts(obj: SceneObject, time_s: float) -> list[Part]:
    """The object's parts at a time, offsets turned to north/east by its heading."""
    heading = math.radians(obj.heading_deg)
    c, s = math.cos(heading), math.sin(heading)
    turn = np.array([[c, s], [-s, c]])  # (x fwd, y stbd) row vectors -> (north, east)
    parts = _class_parts(obj, time_s)
    if obj.cls in ("ice", "polygon"):
        return parts  # outlines given in north/east already
    return [Part(p.name, p.kind, p.outline_m @ turn, p.height_m, p.rgb, p.delta_t_k, p.radius_m) for p in parts]
