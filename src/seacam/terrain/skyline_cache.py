"""Skyline elements of one DSM, kept between frames and recomputed only when the camera has
moved enough to change them (thesis 3.2.1: "cached per position")."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from seacam.geometry import GEOD
from seacam.terrain.dsm import Dsm
from seacam.terrain.skyline_elements import SkylineConfig, SkylineElements, skyline_elements

__all__ = ["SkylineElementsCache"]


@dataclass
class SkylineElementsCache:
    """Skyline elements of one DSM, recomputed only when the camera has moved enough.

    The tolerance: a move of ``angle_tol_rad`` times the distance to the nearest skyline
    element (3.5e-5 rad: its direction then changes by < 0.002 deg), at least
    ``min_move_m``. ``n_computed`` counts the recomputations.
    """

    dsm: Dsm
    config: SkylineConfig = SkylineConfig()
    angle_tol_rad: float = 3.5e-5
    min_move_m: float = 0.1
    n_computed: int = 0
    _elements: SkylineElements | None = field(default=None, repr=False)
    _tolerance_m: float = field(default=0.0, repr=False)

    def get(self, lat_deg: float, lon_deg: float, alt_m: float) -> SkylineElements:
        """Elements for this position (cached unless it moved more than the tolerance)."""
        cached = self._elements
        if cached is not None:
            _, _, moved = GEOD.inv(cached.lon_deg, cached.lat_deg, lon_deg, lat_deg)
            if math.hypot(moved, alt_m - cached.alt_m) <= self._tolerance_m:
                return cached
        elements = skyline_elements(self.dsm, lat_deg, lon_deg, alt_m, self.config)
        nearest = float(np.min(elements.ground_distance_m))
        self._tolerance_m = max(self.min_move_m, nearest * self.angle_tol_rad)
        self._elements = elements
        self.n_computed += 1
        return elements

    @property
    def tolerance_m(self) -> float:
        """The current move tolerance, metres (0 before the first computation)."""
        return self._tolerance_m
